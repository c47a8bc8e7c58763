/* cshell — design-level terms of C-shell design optimization (thesis §3.5, Appendix A.6;
 * docs/equations.md "Design optimization"): the fairness regularizer R_ip, the rest-curvature
 * regularizer R_κ and the minimum flat opening angle constraint, as functions of the design
 * variables q of include/cshell/design.h, with their derivatives.
 *
 * Design note. Conventions shared by every term:
 *  - values are unweighted (the caller applies w_ip, w_κ, and sums the terms);
 *  - every output array (gradient, Hessian-vector product, angles) is overwritten, never
 *    accumulated, as cs_design_vjp does; a NULL output is skipped. The exception is the adapters
 *    to cs_design_term (cshell/design_opt.h), whose callbacks add into their outputs as that
 *    interface asks;
 *  - scales (l0, κ̄0) are constants chosen by the caller, typically at the initial design, so
 *    that they are not differentiated, like E0 of the objective;
 *  - Hessian-vector products are exact where the term is an explicit function of q (R_ip) or of
 *    the rest quantities p (R_κ in p); for R_κ in q only the Gauss-Newton product through the
 *    rest map is offered, because the rest map has no second derivatives (cs_design_opt_hvp adds
 *    the map's curvature itself, so R_κ enters the optimization problem as a term of p).
 * Interpolation points q_ip: the nodes and the k control points of every segment (design.h),
 * numbered as q: node j is point j, control point i of segment s is point nnodes + k s + i. */
#ifndef CSHELL_DESIGN_TERMS_H
#define CSHELL_DESIGN_TERMS_H

#include "cshell/base.h"
#include "cshell/design.h"
#include "cshell/design_opt.h"
#include "cshell/linkage.h"
#include "cshell/stress.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---------------------------------------------------------------------------------- */
/* Fairness regularizer (Appendix A.6, eq. A.3, first term):
 *   R_ip(q) = 1/(2 l0²) ‖L_ip q_ip(q) − q_ip,f‖²
 * over the directed graph of interpolation points: each point receives an edge from each of its
 * neighbours along each of its curves, except that a curve's two end points receive none from
 * that curve (so the boundary does not shrink). A point with no incoming edge, or listed in
 * def.fixed (the user's removed edges), is fixed: its row of L_ip is the identity and q_ip,f
 * holds its position at def.q_ref; any other point has the uniform Laplacian row
 * x_i − mean of its in-neighbours, and 0 in q_ip,f. */
typedef struct cs_fairness_def {
    double l0;            /* length scale (m), > 0: the layout's or the deployed bounding-box diagonal */
    const double *q_ref;  /* design variables giving the fixed points' positions q_ip,f (required; copied) */
    int64_t nfixed;       /* extra fixed points, default 0 */
    const int64_t *fixed; /* their point indices (0 .. cs_fairness_npoints - 1); copied */
} cs_fairness_def;

/* Defaults: l0 = 1, no reference (must be set), no extra fixed points. */
cs_fairness_def cs_fairness_def_default(void);

typedef struct cs_fairness cs_fairness;

/* Build the graph of design d (topology copied: d may be destroyed afterwards) and the fixed
 * positions from def->q_ref. CS_ERR_INVALID for a bad l0, a non-finite or degenerate q_ref
 * (coincident consecutive nodes) or a fixed index out of range. */
cs_fairness *cs_fairness_create(const cs_design *d, const cs_fairness_def *def, cs_error *err);
/* Free and null the pointer. */
void cs_fairness_destroy(cs_fairness **f);
/* Number of interpolation points (nnodes + k nsegments) and of design variables. */
int64_t cs_fairness_npoints(const cs_fairness *f);
int64_t cs_fairness_nvars(const cs_fairness *f);
/* Whether point i is fixed. */
bool cs_fairness_fixed(const cs_fairness *f, int64_t point);
/* Interpolation points q_ip(q) (2 per point). CS_ERR_INVALID as cs_fairness_eval. */
cs_status cs_fairness_points(const cs_fairness *f, const double *q, double *xy, cs_error *err);
/* R_ip at q into *value, and ∂R_ip/∂q into grad (nvars, may be NULL). CS_ERR_INVALID for a
 * NULL or non-finite q or coincident consecutive nodes. */
cs_status cs_fairness_eval(const cs_fairness *f, const double *q, double *value, double *grad, cs_error *err);
/* hv = (∂²R_ip/∂q²) v at q (exact: includes the curvature of q ↦ q_ip through the chord normals). */
cs_status cs_fairness_hvp(const cs_fairness *f, const double *q, const double *v, double *hv, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Rest-curvature regularizer (Appendix A.6, eq. A.3, second term):
 *   R_κ(p) = 1/(2 κ̄0) p_κᵀ L p_κ = 1/(2 κ̄0) Σ_(u,v) |κ̄_u − κ̄_v|²
 * p_κ: the rest curvatures κ̄_i (both components) of the interior vertices i = 1..N−1 of every
 * segment rod in the rest vector p of cs_design_rest_params; L: the uniform (combinatorial)
 * Laplacian of the path graph along each rod: vertices i, i+1 of a segment, and, where a curve
 * goes on through a joint, vertex N−1 of the arriving segment and vertex 1 of the leaving one
 * (the two ends of their shared joint edge, consecutive vertices of the rod). Its gradient is
 * (1/κ̄0) L p_κ, row i of which is deg_i (κ̄_i − mean of its neighbours): the deviation from the
 * neighbours' average that §3.5 describes. The p-level functions take either layout of p: the
 * design's rest vector (n = cs_design_rest_nparams, joint positions at the end) or the linkage's
 * rest parameters (n = nsegments (5N − 3) = cs_linkage_nparams of the design's flat linkage). */

/* κ̄0 of the thesis: the mean rest length of the segment rods, (1/nsegments) Σ_s Σ_j l̄_s^j, from
 * p (n entries, either layout). CS_ERR_INVALID for a length mismatch. */
cs_status cs_curvature_reg_scale(const cs_design *d, const double *p, int64_t n, double *kappa0, cs_error *err);
/* R_κ(p) into *value and ∂R_κ/∂p into grad (n entries, zero outside p_κ; may be NULL).
 * CS_ERR_INVALID for a length mismatch, kappa0 <= 0 or non-finite p. */
cs_status cs_curvature_reg_eval(const cs_design *d, const double *p, int64_t n, double kappa0, double *value,
                                double *grad, cs_error *err);
/* hv = (1/κ̄0) L v (n entries; exact, R_κ is quadratic in p). */
cs_status cs_curvature_reg_hvp(const cs_design *d, const double *v, int64_t n, double kappa0, double *hv,
                               cs_error *err);
/* R_κ(p(q)) and its gradient in q (nvars, may be NULL): ∂R/∂p chained with cs_design_rest_vjp. */
cs_status cs_curvature_reg_eval_q(cs_design *d, const double *q, double kappa0, double *value, double *grad,
                                  cs_error *err);
/* Gauss-Newton product hv = Jᵀ (1/κ̄0) L J v, J = ∂p/∂q (cs_design_rest_jvp then _vjp): positive
 * semi-definite; omits (∂R/∂p)·(∂²p/∂q²) v, which the rest map does not provide. */
cs_status cs_curvature_reg_gn_hvp_q(cs_design *d, const double *q, double kappa0, const double *v, double *hv,
                                    cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* The regularizers as design terms of the optimization problem (cshell/design_opt.h): their eval
 * adds the gradient into gq (R_ip) or gp (R_κ, with respect to the linkage's rest parameters), and
 * their hvp adds the exact ∂²/∂q² dq (R_ip) or ∂²/∂p² dp (R_κ); the problem carries the p parts
 * to q, with the rest map's own curvature. The contexts are borrowed and must outlive the term. */
cs_design_term cs_fairness_design_term(cs_fairness *f, double weight);

/* Context of the R_κ term: the design (for its rod topology) and κ̄0. */
typedef struct cs_curvature_reg_term {
    const cs_design *design;
    double kappa0; /* > 0 (cs_curvature_reg_scale at the initial design) */
} cs_curvature_reg_term;
cs_design_term cs_curvature_reg_design_term(cs_curvature_reg_term *ctx, double weight);

/* ---------------------------------------------------------------------------------- */
/* Flat opening angles and the minimum angle constraint (§3.5).
 * α_j: the opening angle of joint j (joints in node order, cs_design_node_joint) of the flat
 * linkage cs_linkage_create builds from cs_design_to_linkage_def(d, q, …), exactly as the linkage
 * defines it: from the rest joint-edge tangent of the joint's family-0 curve (families: the
 * two-colouring of the curve graph, roots in curve order, as the linkage colours its rods) to that
 * of its family-1 curve, counter-clockwise about +z, in (0, π]. The joint-edge tangents are
 * rebuilt from the rest quantities p(q) (edge lengths and turning angles φ = 2 atan(κ̄/2) of
 * every segment rod, placed by the segment's chord between its nodes), so α is piecewise smooth
 * in q exactly where p is. (cs_layout_opening_angles of design_family.h differs: spline tangents,
 * first curve to second in curve order.) */

/* α (cs_design_njoints entries). CS_ERR_INVALID as cs_design_rest_params, for a non-bipartite
 * curve graph, or for parallel curves at a joint (|sin α| <= 1e-9, as the linkage refuses). */
cs_status cs_flat_angles(cs_design *d, const double *q, double *alpha, cs_error *err);
/* gq = (∂α/∂q)ᵀ w (w: njoints entries; gq: nvars, overwritten). */
cs_status cs_flat_angles_vjp(cs_design *d, const double *q, const double *w, double *gq, cs_error *err);

/* Smooth minimum −LSE(x, s) = −s log Σ_i exp(−x_i/s), computed as min x − s log Σ exp(−(x_i − min x)/s),
 * within [min x − s log n, min x]; grad (n, may be NULL): its gradient, the softmax weights
 * (non-negative, summing to 1). n >= 1, s > 0. */
double cs_soft_min(int64_t n, const double *x, double s, double *grad);

/* The constraint c(q) = −LSE(α(q), s) − ε >= 0 (§3.5). With the linkage's convention a joint whose
 * curves become parallel the other way round has α → π instead of 0; two_sided also keeps those
 * away, taking the smooth minimum over the 2 njoints values α_j and π − α_j. */
typedef struct cs_min_angle_def {
    double s;        /* LSE smoothing (rad), > 0; default 0.01 (§3.5) */
    double epsilon;  /* minimum angle ε (rad), default π/128 */
    bool two_sided;  /* also bound π − α_j; default false (the thesis bounds α_j only) */
} cs_min_angle_def;

/* Defaults: s = 0.01, ε = π/128, one-sided. */
cs_min_angle_def cs_min_angle_def_default(void);
/* c(q) into *value, ∂c/∂q into grad (nvars, may be NULL), and every α_j into alpha (njoints, may be
 * NULL). CS_ERR_INVALID as cs_flat_angles, for a design without joints, or for s <= 0 or a
 * non-finite ε. */
cs_status cs_min_angle_constraint(cs_design *d, const double *q, const cs_min_angle_def *def, double *value,
                                  double *grad, double *alpha, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Smoothed maximum of the von Mises stress of a linkage state: the p-norm
 * S = ‖σ‖_p = (Σ_v σ_v^p)^(1/p) over the per-vertex values of cs_linkage_von_mises, computed as
 * σ_max (Σ (σ_v/σ_max)^p)^(1/p), within [σ_max, n^(1/p) σ_max]. exponent >= 1; max (may be NULL)
 * receives σ_max. When gq / gp are not NULL they receive dS/dq (cs_linkage_nvars entries; q must be
 * an accepted state) and ∂S/∂p (cs_linkage_nparams entries) through cs_linkage_von_mises_vjp with
 * the weights ∂S/∂σ_v = (σ_v/S)^(p−1) (0 for a zero stress). */
cs_status cs_linkage_von_mises_pnorm(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                                     double exponent, double *value, double *max, double *gq, double *gp,
                                     cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
