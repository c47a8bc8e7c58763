/* cshell — planarization, the first step of inverse design (thesis §3.6 "Planarization",
 * Appendix A.5; docs/equations.md "Planarization"): from a target surface patch S(u, v) and a
 * regular grid topology, a flat layout of joints c_i ∈ R² and their places (u_i, v_i) on the
 * surface such that a linkage joining the flat joints deploys onto c̄_i = S(u_i, v_i).
 *
 * Design note. The grid follows the uv-isolines (topology "a": rows along u, columns along v) or
 * isolines turned by π/4 (topology "b": the points of a rows × cols uv-grid with i + j even,
 * joined along the two diagonals; corner points on one diagonal are free ends), both built by the
 * lattice families of cshell/design_family.h on the unit square, read as (u, v). Family A is the
 * one whose direction turns counter-clockwise (in uv and in the flat layout) onto family B's, so
 * that the corners 1, 2, 3, 4 of every grid quadrilateral (joint, its A neighbour, their common
 * neighbour, its B neighbour) run counter-clockwise.
 *
 * Variables x = [c_0 (x, y), …, c_{n-1} | u_0, v_0, …, u_{n-1}, v_{n-1}] (4n, n joints). The
 * objective is E = E_len + E_α + E_eq + E_bnd (eq. 3.6):
 *   E_len (eq. 3.7)  w_len / (2 l̄0²) Σ_edges (‖c_b − c_a‖ − ‖c̄_b − c̄_a‖)²
 *   E_α   (eq. 3.8)  w_α / 2 Var_q[Δα_q], Δα_q = ∠(c̄_2 − c̄_1, c̄_4 − c̄_1) − ∠(c_2 − c_1, c_4 − c_1)
 *                    (eq. 3.9; signed angles: in the plane, and about the surface normal
 *                    S_u × S_v at (u_1, v_1) on the surface)
 *   E_eq  (eq. 3.10) w_eq / (2 (Y A0)²) ‖∂E/∂c̄ − λ* ∂ᾱ/∂c̄‖²: the straight-segment linkage, one
 *                    discrete elastic rod per curve with the joints as its vertices, rest
 *                    lengths and rest curvatures from the flat joints (rest twist 0), deformed
 *                    onto c̄ with the material angles θ* that minimize its energy (Newton on θ,
 *                    started with d2 along the surface normal); ᾱ(c̄) the mean opening angle at
 *                    the joints on two curves (the angle between the curves' directions, central
 *                    differences of the joints along each curve); λ* the uniform torque that
 *                    minimizes the residual, in closed form; its gradient through θ* by the
 *                    adjoint (A.5: (∂²E/∂θ²) y = −(∂²E/∂θ∂c̄) r, one solve per rod)
 *   E_bnd (eq. 3.11) w_bnd / (2 l̄0²) Σ_boundary ‖c̄_b − c̄_b^tar‖², the targets the initial
 *                    boundary joints on the surface
 * with l̄0 the mean length of the curves on the surface at the start (§3.6) and Y A0 the beams'
 * axial stiffness. Constraints: u, v ∈ [0, 1], and for every quadrilateral of the flat layout
 *   c_q = (max(min(A_412, A_234), min(A_123, A_341)) − ε_area |S|) / A_ref ≥ 0   (eq. A.1)
 * (A_ijk the signed areas of its triangles, |S| the surface's area, A_ref the mean quadrilateral
 * area of the initial flat layout): one of its two triangulations has two positively oriented
 * triangles. The constraint is piecewise smooth; its gradient is that of the active branch.
 *
 * Initialization (§3.6): joints on the surface at their grid places (u, v); flat joints on a
 * sheared grid, an affine image of the uv-grid whose family directions meet at shear_deg and
 * whose edges have, per family, the mean length of that family's edges on the surface (the sides
 * of the sheared grid match the mean deployed polyline lengths).
 *
 * The optimizer is cs_opt_minimize (cshell/optimizer.h) on scaled variables: c in units of the
 * initial flat edge length, u and v in units of the grid spacing. An object keeps scratch for its
 * evaluations: one object must not be used from two threads. */
#ifndef CSHELL_PLANARIZE_H
#define CSHELL_PLANARIZE_H

#include "cshell/base.h"
#include "cshell/design_family.h"
#include "cshell/optimizer.h"
#include "cshell/rod.h"
#include "cshell/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cs_plan_topology {
    CS_PLAN_ISOLINES = 0, /* "a": curves along the uv-isolines */
    CS_PLAN_DIAGONAL = 1  /* "b": curves along the isolines turned by π/4 */
} cs_plan_topology;

/* The target surface of a triangle mesh (name: its source in messages): cs_surface_from_mesh on
 * the mesh's texture coordinates, or, for a mesh without them, on its harmonic chart onto the
 * unit square (cs_mesh_square_chart; CS_ERR_INVALID naming the source when the mesh is no disk). */
cs_surface *cs_planarize_mesh_surface(const cs_trimesh *mesh, const char *name, cs_error *err);

/* Options of a planarization. */
typedef struct cs_planarize_def {
    cs_plan_topology topology; /* default CS_PLAN_ISOLINES */
    int64_t rows, cols;        /* the uv-grid: rows of points along v, columns along u, each 2..200
                                  (b: 3..200); default 10 × 10 */
    double shear_deg;          /* angle between the families in the initial flat grid, (0, 180); default 60 */
    double w_len, w_alpha, w_eq, w_bnd; /* term weights (thesis defaults 5e3, 5, 1e-2, 5), each >= 0 */
    double area_eps;           /* ε_area of the quadrilateral constraint, in [0, 0.01); default 1e-5 */
    cs_rod_edge_props props;   /* the beams of the straight-segment linkage (E_eq); EA (= Y A0, the
                                  force scale), B and GJ must be set (cs_rod_edge_props_from_section) */
} cs_planarize_def;

/* Defaults (documented per field; props zero: to be set). */
cs_planarize_def cs_planarize_def_default(void);
/* Name of a topology ("a", "b"). */
const char *cs_plan_topology_name(cs_plan_topology t);
/* Topology by name ("a" or "b"); false when unknown. */
bool cs_plan_topology_from_name(const char *name, cs_plan_topology *out);

typedef struct cs_planarize cs_planarize;

/* The grid on surface s (borrowed: it must outlive the object), its initialization and the rods
 * of E_eq. CS_ERR_INVALID for bad options or a surface singular at a grid point (no normal). */
cs_planarize *cs_planarize_create(const cs_surface *s, const cs_planarize_def *def, cs_error *err);
/* Free and null the pointer (accepts a pointer to NULL). */
void cs_planarize_destroy(cs_planarize **p);

/* Sizes: joints (grid points, free ends included), variables (4 per joint), curves, grid edges
 * (consecutive joints of a curve), quadrilaterals (= constraints). */
int64_t cs_planarize_njoints(const cs_planarize *p);
int64_t cs_planarize_nvars(const cs_planarize *p);
int64_t cs_planarize_ncurves(const cs_planarize *p);
int64_t cs_planarize_nedges(const cs_planarize *p);
int64_t cs_planarize_nquads(const cs_planarize *p);
/* Curve c's joints (*n of them, in order; owned by p) and its family (0: A, 1: B); curves of
 * family A come first. */
const int64_t *cs_planarize_curve(const cs_planarize *p, int64_t c, int64_t *n, int *family);
/* The quadrilaterals' corners 1..4, counter-clockwise (4 joints each; owned by p). */
const int64_t *cs_planarize_quads(const cs_planarize *p);
/* Whether joint j is first or last on one of its curves (the joints of E_bnd). */
bool cs_planarize_boundary(const cs_planarize *p, int64_t j);
/* The initialization x0 (nvars entries, owned by p). */
const double *cs_planarize_initial(const cs_planarize *p);
/* l̄0, the mean length of the curves on the surface at the start (m). */
double cs_planarize_length_scale(const cs_planarize *p);

/* The terms at x. */
typedef struct cs_planarize_terms {
    double len, alpha, eq, bnd, total;
} cs_planarize_terms;
/* The objective at x (nvars entries) with its terms (may be NULL) and gradient (nvars entries,
 * may be NULL). CS_NOT_CONVERGED when x cannot be evaluated (a flat edge of zero length or folded
 * back, a deployed edge reversed from its start, θ* not found or not a minimum), CS_ERR_INVALID
 * for a non-finite x. Allocates nothing. */
cs_status cs_planarize_eval(cs_planarize *p, const double *x, cs_planarize_terms *terms, double *grad, cs_error *err);
/* The quadrilateral constraints c (nquads entries) at x and, when jac is not NULL, their Jacobian
 * (nquads × nvars, row-major; only the flat coordinates have entries). */
void cs_planarize_constraints(const cs_planarize *p, const double *x, double *c, double *jac);
/* The deployed joints c̄ = S(u, v) at x (3 per joint). */
void cs_planarize_deployed(const cs_planarize *p, const double *x, double *xyz);

/* What a layout achieves. */
typedef struct cs_planarize_metrics {
    double length_dev_max, length_dev_mean; /* |‖c_b − c_a‖ − ‖c̄_b − c̄_a‖| / ‖c̄_b − c̄_a‖ over the edges */
    double force_max, force_mean;           /* |r_j|, the residual force at each joint (N) */
    double torque;                          /* λ* (N m) */
    double flat_angle_min, flat_angle_max;  /* opening angles of the flat joints on two curves (rad), from
                                               family A's direction counter-clockwise to B's */
    double deployed_angle_mean;             /* mean opening angle on the surface, ᾱ (rad) */
    double min_constraint;                  /* smallest c_q */
} cs_planarize_metrics;
/* The metrics at x; CS_NOT_CONVERGED as cs_planarize_eval. */
cs_status cs_planarize_measure(cs_planarize *p, const double *x, cs_planarize_metrics *m, cs_error *err);

/* The optimizer options of a planarization: cs_opt_def_default (Newton–CG on its L-BFGS model, at
 * most 1000 iterations) with ftol_rel 1e-9 (once the segment lengths match, the objective falls
 * slowly along a flat valley of layouts: the iteration budget usually ends a run). */
cs_opt_def cs_planarize_opt_def_default(void);
/* Minimize E subject to the constraints from x (in: start, e.g. cs_planarize_initial; out: the
 * best feasible point) with cs_opt_minimize and options opt (NULL: cs_planarize_opt_def_default).
 * Returns like cs_opt_minimize. */
cs_status cs_planarize_solve(cs_planarize *p, const cs_opt_def *opt, double *x, cs_opt_report *report, cs_error *err);
/* cs_planarize_solve calling on_iteration(ctx, it) after every iteration (it->z: the optimizer's
 * scaled variables; it->f: E); returning false stops the run cleanly (CS_OPT_STOPPED, x the best
 * feasible point so far), e.g. to report progress and cancel an interactive solve. */
cs_status cs_planarize_solve_watched(cs_planarize *p, const cs_opt_def *opt,
                                     bool (*on_iteration)(void *ctx, const cs_opt_iteration *it), void *ctx, double *x,
                                     cs_opt_report *report, cs_error *err);

/* The flat layout at x as a design layout (cshell/design_family.h; free with cs_layout_free): the
 * joints as nodes centred on their bounding box, the curves (family A first), k control points
 * per segment with zero offsets (splines through the joints). */
cs_status cs_planarize_layout(const cs_planarize *p, const double *x, int64_t control_points, cs_layout *out,
                              cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
