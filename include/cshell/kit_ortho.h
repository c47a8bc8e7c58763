/* cshell — orthogonal gridshells (thesis §5.6 "Orthogonal Grids", Appendix B.4; docs/kit.md
 * "Orthogonal gridshells"): elastic lamellas whose strong axis is normal to a design surface,
 * joined at rotational crossings, each lamella piecewise straight with exactly one rigid corner
 * between neighbouring joints: the second structure family of the kit of parts (cshell/kit.h).
 *
 * Design note (layout, Appendix B.4: "tracing uv-isolines on the target surface and converting
 * them into piecewise straight beams"). On a patch S(u, v) (cshell/surface.h) the lamellas are the
 * n_v isolines of constant v_k = k / (n_v − 1) (along S_u: rod family A) and the n_u isolines of
 * constant u_i = i / (n_u − 1) (along S_v: family B); joint (i, k), index k n_u + i, sits at
 * S(u_i, v_k) with the joint normal the surface normal S_u × S_v / |S_u × S_v|, so that rod A's
 * tangent turns to rod B's by about +90° and every rod ends at its boundary joints. Between
 * neighbouring joints a and b of a rod the corner c lies on the line where the tangent planes of S
 * at a and b meet, at the point nearest (least squares) to the rod's two tangent lines there
 * (a + s t_a, b + s t_b, t the isoline's unit tangent): each straight piece then lies in its
 * joint's tangent plane, so d2 = the joint normal is normal to it, and where the tangent lines
 * meet (a circular arc, a flat patch) both pieces are the isoline's tangents. A tiny pull (1e-8
 * of the squared distances) towards the surface point at the interval's mid parameter m picks
 * the corner where the lines leave it free (a straight isoline: c = m). Where the tangent planes
 * are parallel (a flat patch) the corner lies in the common plane; where the result is not ahead
 * of both joints (between 5 % and 200 % of the chord from each) the corner is m itself, counted
 * (cs_kit_ortho_fallbacks).
 *
 * Elements and rest state: those of the rationalized C-shells (cshell/kit.h: linear elements of
 * two lengths per (rod, joint), end elements of one length at a rod's boundary joints, one
 * angular element per segment), the same rest map, the same stiffened corners. The lamellas are
 * planar strips (thesis §5.2: "curved planar lamellas"): at rest straight pieces without twist
 * whose only rest curvature is the corner's turn in the lamella's plane, about d1, κ̄ = (0,
 * 2 tan(θ/2)) (the C-shells' corner turns about d2). The initial θ is the layout's: 2 tan(θ/2) =
 * κ_2 = −½ κb · (d1_in + d1_out) at the corner, κb = 2 u × v / (1 + u · v) for the unit pieces
 * u, v and d1 = d2 × t on each piece. The layout's turn about d2 (the isoline's geodesic
 * curvature) and its twist are not rest quantities: the lamellas reach them by bending about
 * their weak axis and twisting, which is what the equilibrium measures. The section's strong
 * axis must be along d2 (B_vv >= B_uu, cshell/rod.h: u along d1, v along d2).
 *
 * Equilibrium (thesis §5.6: rigid motion ruled out as for umbrella meshes, by attraction, not by
 * pinning; no deployment). The assembled grid's equilibrium from the layout, every variable free,
 * with the joints attracted to S (the closest point on S sampled as a triangle mesh, vertices at
 * the joints' parameters, cshell/target.h) and, much more weakly, to the layout's joints
 * (cs_linkage_set_attraction; it removes the motions along S that a symmetric S leaves free, and
 * the shear mechanism of a flat grid): per joint ½ w Y V0 / l0² d², l0 the joints' bounding-box
 * diagonal, as the thesis's weight 1e-5 on E / Y V0 (§3.4). */
#ifndef CSHELL_KIT_ORTHO_H
#define CSHELL_KIT_ORTHO_H

#include "cshell/base.h"
#include "cshell/kit.h"
#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "cshell/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How to lay out an orthogonal grid. */
typedef struct cs_kit_ortho_def {
    int64_t nu, nv;              /* isolines of constant u and of constant v (>= 2 each); default 5, 5 */
    int64_t edges_per_segment;   /* N edges per segment rod (>= 5); default 10 */
    cs_rod_edge_props props;     /* the lamellas' edges (strong axis along d2: B_vv >= B_uu, |B_uv| <= 1e-9 B_vv);
                                    default zero: must be set */
    cs_kit_rational_def rational; /* corner stiffness and the equilibrium's Newton options; default
                                    cs_kit_rational_def_default() */
    double surface_weight;       /* w of the joints' attraction to S; default 1e-5 */
    double position_weight;      /* w of the joints' attraction to the layout's joints; default 1e-7 */
    int64_t mesh_refinement;     /* S sampled as a mesh of k (n_u − 1) × k (n_v − 1) cells, 1..256; default 16 */
} cs_kit_ortho_def;

/* Defaults (documented per field above). */
cs_kit_ortho_def cs_kit_ortho_def_default(void);

/* What an equilibrium of the grid measures (at the linkage's current state). */
typedef struct cs_kit_ortho_eval {
    double energy;         /* elastic energy E (J), the attractions excluded */
    double energy_rel;     /* E / Y V0 */
    double attraction;     /* both attractions (J) */
    double residual;       /* |∇(E + attractions)| over all variables (N or N m) */
    double max_deviation;  /* largest joint distance to S over l0 */
    double rms_deviation;  /* rms joint distance to S over l0 */
    double max_vertex_deviation; /* largest distance to S over l0 of the rod vertices between the joints
                                    (corners included; not the joint edges' ends past a boundary joint) */
    double length;         /* l0 (m) */
    int iterations;        /* Newton iterations of the last solve (0 before one) */
} cs_kit_ortho_eval;

typedef struct cs_kit_ortho cs_kit_ortho;

/* The orthogonal grid of def on surface s (borrowed; it must outlive the grid), its linkage at the
 * layout with the rest parameters of the initial q̃ (design note) and both attractions set.
 * CS_ERR_INVALID names the field of a bad def, a singular normal at a joint, or a piece not longer
 * than half its joint edge. */
cs_kit_ortho *cs_kit_ortho_create(const cs_surface *s, const cs_kit_ortho_def *def, cs_error *err);
/* Free and null. */
void cs_kit_ortho_destroy(cs_kit_ortho **o);
/* The rationalization (owned by o): q̃, its elements, the rest map and the linkage (cshell/kit.h). */
cs_kit_rational *cs_kit_ortho_rational(cs_kit_ortho *o);
/* The layout as a linkage definition (owned by o): joints on S with the surface normals, every
 * segment's polyline its straight pieces (joint, corner, joint), the def's edge properties (the
 * corners' stiffening is the rationalization's, not the layout's), no pin, plain opening angles. */
const cs_linkage_def *cs_kit_ortho_layout(const cs_kit_ortho *o);
/* Corners placed at the mid-parameter surface point because the tangent-plane construction gave
 * none ahead of both joints (design note). */
int64_t cs_kit_ortho_fallbacks(const cs_kit_ortho *o);
/* The equilibrium of the assembled grid from the linkage's current state (design note); the
 * linkage is left there and ev (may be NULL) measures it; rep (may be NULL) gets Newton's report.
 * CS_NOT_CONVERGED (the linkage at Newton's last state) when the solve does not converge or ends
 * unstable; the solve's fatal statuses. */
cs_status cs_kit_ortho_solve(cs_kit_ortho *o, cs_newton_report *rep, cs_kit_ortho_eval *ev, cs_error *err);
/* Measure the linkage's current state (ev->iterations 0). */
cs_status cs_kit_ortho_measure(cs_kit_ortho *o, cs_kit_ortho_eval *ev, cs_error *err);

/* Design note (preservation energy, thesis eq. 5.10–5.11 without deployment, Appendix B.1–B.2).
 * For the grid at q̃ (cs_kit_rational of cs_kit_ortho_rational), x* is its equilibrium
 * (cs_kit_ortho_solve) at the rest quantities r(q̃) and
 *   F(q̃) = E(x*) / E0 + w_T T(x*),   T = (1 / (2 n_j l0²)) Σ_j d(x_j, S)²,
 * E the linkage's energy with the attractions (they are 1e-5 of it at most), E0 = E at the initial
 * q̃, d the distance to S (its mesh), l0 the layout joints' diagonal: both terms scale-free as
 * Appendix B.2 asks, √(2T) the rms joint distance to S over l0. The adjoint (Appendix B.1):
 * H λ = ∂F/∂x = ∇E / E0 + w_T ∇T with the solve's factorization (every variable free), then
 * dF/dr = ∂E/∂r / E0 − λᵀ ∂²E/∂x∂r and dF/dq̃ = (∂r/∂q̃)ᵀ dF/dr (cs_kit_rational_rest_vjp).
 * Every evaluation starts from the warm start (the equilibrium at the initial q̃, or the one that
 * cs_kit_ortho_preserve_accept made it), so that repeated evaluations at one q̃ agree (finite
 * differences) and an optimizer moves it only at its accepted iterates; while following
 * (cs_kit_ortho_preserve_follow, off by default) every successful evaluation becomes the warm start.
 *
 * The stages (cs_kit_opt, cshell/kit.h) take a grid as a design of the family "orthogonal grid"
 * (cs_kit_ortho_design): F and its gradient as above, the warm start its q̃ and equilibrium. The
 * C-shells' continuation inside an evaluation is not needed here (no deployment: one solve from a
 * near equilibrium); stage 2's jump onto the parts is reached in steps (cs_kit_design_reach). */

/* Options of the preservation energy. */
typedef struct cs_kit_ortho_preserve_def {
    double w_target; /* w_T; default 1e4 (as cs_kit_preserve_def: a 1 % rms distance costs 0.5) */
} cs_kit_ortho_preserve_def;

/* Defaults (documented per field above). */
cs_kit_ortho_preserve_def cs_kit_ortho_preserve_def_default(void);

/* What one evaluation of F measured. */
typedef struct cs_kit_ortho_preserve_eval {
    double F;              /* energy_term + target_term */
    double energy_term;    /* E(x*) / E0 */
    double target_term;    /* w_T T */
    double energy;         /* E(x*) (J) */
    double deviation;      /* √(2T): rms joint distance to S over l0 */
    int newton_iterations;
} cs_kit_ortho_preserve_eval;

/* Start the preservation energy: the equilibrium at the initial q̃ from the linkage's state becomes
 * the warm start and sets E0. CS_ERR_INVALID for a bad def or a start without energy; the solve's
 * status. May be called again (a new start). */
cs_status cs_kit_ortho_preserve_start(cs_kit_ortho *o, const cs_kit_ortho_preserve_def *def, cs_error *err);
/* F at q̃ (the rationalization's nvars entries) from the warm start, ev (may be NULL) its terms, and
 * when grad is not NULL dF/dq̃ (nvars entries, overwritten) by the adjoint (design note). The linkage
 * is left at x*. CS_NOT_CONVERGED when the solve fails or ends unstable; CS_ERR_INVALID for a q̃ the
 * rationalization refuses or before the start. */
cs_status cs_kit_ortho_preserve(cs_kit_ortho *o, const double *qt, cs_kit_ortho_preserve_eval *ev, double *grad,
                                cs_error *err);
/* Make the last successful evaluation's equilibrium the warm start. */
void cs_kit_ortho_preserve_accept(cs_kit_ortho *o);
/* E0 (J). */
double cs_kit_ortho_preserve_energy0(const cs_kit_ortho *o);
/* Whether every successful evaluation becomes the warm start (default off). */
void cs_kit_ortho_preserve_follow(cs_kit_ortho *o, bool follow);
/* The grid (borrowed, its preservation energy started) as a design of the stages (cshell/kit.h
 * design note "structure families"; its rest_energy and energy both E(x*)). */
cs_kit_design cs_kit_ortho_design(cs_kit_ortho *o);

#ifdef __cplusplus
}
#endif
#endif
