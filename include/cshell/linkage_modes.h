/* cshell — modes of a linkage at its accepted state: the lowest eigenpairs of the reduced Hessian,
 * H_ff v = λ v, or H_ff v = λ M_ff v with a lumped mass (cshell/eigen.h; docs/equations.md
 * "Modes and branch switching").
 *
 * Design note. H_ff is the Hessian on the free variables of a fixed mask (by default the
 * linkage's own: a pinned joint removes the rigid motions, ᾱ is held in average-angle mode), the
 * system the Newton solver factors; an attraction or joint potential set on the linkage is part of
 * it, and so are the charts of tilted sliding planes in its loads (cshell/linkage_loads.h: H in
 * the charts' variables, the modes mapped back to q). Its lowest eigenvalue says whether the state is stable (> 0), at a bifurcation or fold (≈ 0)
 * or a saddle (< 0), and its eigenvector is the critical mode (buckling, snap-through); with the
 * mass, λ = ω² are the squared angular frequencies of small vibrations.
 *
 * Lumped mass (cs_linkage_lumped_mass): the rod masses of cs_rod_lumped_mass (half of each edge's
 * ρA l̄ on each vertex coordinate, the edge's polar inertia on its θ) carried to the reduced
 * variables by the joint maps, M_q = diag(Jᵀ M_rod J) with J = ∂x_rod / ∂q at the accepted state:
 * a joint's p gets the mass of its joint edges' vertices, ω and α their rotational inertia about
 * the joint (and the joint edges' θ inertia), ℓ_A, ℓ_B a quarter of their vertex masses each (the
 * vertices move by ±½ t), a_k and ᾱ the inertia of every opening angle they enter. The two
 * segments of a rod that overlap on a joint edge each carry half of it (as its stiffness). The unit
 * mass metric (ρA = 1 kg/m everywhere) weighs lengths and rotations by the geometry alone; static
 * analyses (branch switching in cs_linkage_deploy) use it, so that the density, absent from an
 * equilibrium, does not change their result. */
#ifndef CSHELL_LINKAGE_MODES_H
#define CSHELL_LINKAGE_MODES_H

#include "cshell/base.h"
#include "cshell/eigen.h"
#include "cshell/linkage.h"
#include "cshell/sparse.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The metric M of H_ff v = λ M v. */
typedef enum cs_modes_metric {
    CS_MODES_IDENTITY = 0,  /* M = I (units of q mixed: metres and radians) */
    CS_MODES_MASS = 1,      /* the lumped mass from the edges' ρA (every free variable needs a mass) */
    CS_MODES_UNIT_MASS = 2  /* the lumped mass with ρA = 1 kg/m (geometry only) */
} cs_modes_metric;

/* Options of the modes of a linkage. */
typedef struct cs_linkage_modes_def {
    cs_modes_metric metric; /* default CS_MODES_UNIT_MASS */
    const bool *fixed;      /* nvars (borrowed, read at creation): the eliminated variables; default NULL =
                               cs_linkage_fixed (the Newton solver's) */
    cs_eigen_def eigen;     /* default cs_eigen_def_default() */
} cs_linkage_modes_def;

/* Default options (documented per field above). */
cs_linkage_modes_def cs_linkage_modes_def_default(void);

/* Lumped mass of every variable at the accepted state into m (nvars entries; header note; kg for
 * positions and lengths, kg m² for angles). unit_density: ρA = 1 kg/m on every edge. */
cs_status cs_linkage_lumped_mass(cs_linkage *lk, bool unit_density, double *m, cs_error *err);

/* Reusable modes of one linkage: the mask, the reduced pattern and its analysis, the eigen-solver. */
typedef struct cs_linkage_modes cs_linkage_modes;

/* Create for lk (def NULL = defaults); the linkage must outlive it. */
cs_linkage_modes *cs_linkage_modes_create(const cs_linkage *lk, const cs_linkage_modes_def *def, cs_error *err);
/* Free and null the pointer. */
void cs_linkage_modes_destroy(cs_linkage_modes **m);
/* The nev lowest eigenpairs at lk's accepted state: values ascending (nev), modes optional (nev
 * columns of nvars, column k at k nvars, zero on the fixed variables, M-orthonormal on the free
 * ones; in q: a tilted sliding plane's joint moves along its plane). hessian: the full Hessian at
 * that state in cs_linkage_model's variables (cs_newton_hessian after a solve, pattern of
 * cs_linkage_hessian_pattern), or NULL to assemble it. Statuses as cs_eigen_lowest; CS_ERR_INVALID
 * also when the mass metric meets a variable without mass (a material without density). */
cs_status cs_linkage_modes_lowest(cs_linkage_modes *m, cs_linkage *lk, const cs_sparse *hessian, int nev,
                                  double *values, double *modes, cs_eigen_report *report, cs_error *err);
/* One-off cs_linkage_modes_create, cs_linkage_modes_lowest (Hessian assembled), destroy. */
cs_status cs_linkage_lowest_modes(cs_linkage *lk, const cs_linkage_modes_def *def, int nev, double *values,
                                  double *modes, cs_eigen_report *report, cs_error *err);

/* The retracted point qc + a dir (nvars each) into out, its energy returned (INFINITY where not finite). */
double cs_linkage_line_point(cs_linkage *lk, const double *qc, const double *dir, double a, double *out);
/* The push a > 0 along ±dir (a mode) from the critical state qc that minimizes the even part of the
 * energy along the retracted line (docs/equations.md "Modes and branch switching"); size: the
 * layout's length (m); work: nvars scratch. */
double cs_linkage_branch_amplitude(cs_linkage *lk, const double *qc, const double *dir, double size, double *work);

#ifdef __cplusplus
}
#endif
#endif
