/* cshell — von Mises stress of rod states (thesis Appendix A.3; docs/equations.md "Stress").
 *
 * Design note: this is the only definition of stress in cshell; single rods (scenarios) and
 * linkage segments both call cs_rod_von_mises. At a rod vertex the stress is evaluated once per
 * incident edge j, with that edge's own strain, and the values are averaged with the incident
 * edges' rest lengths l̄^j as weights (Appendix A.3: curvature lives at vertices, frames on edges):
 *   axial strain   ε^j = l^j / l̄^j − 1,
 *   curvature      (κ^j − κ̄^j) s^j / ℓ̄_i, with κ^j = (κb·d2^j, −κb·d1^j) in edge j's own material
 *                  frame; the rest value κ̄^j follows from the rod's rest curvature κ̄_i (averaged
 *                  frames, Bergou 2010) and rest twist m̄_i exactly: the two edge frames differ by
 *                  the twist m about the tangent, so κ^{i−1} = R(m/2) κ_i / cos(m/2) and
 *                  κ^i = R(−m/2) κ_i / cos(m/2), and the same at rest with m̄, κ̄;
 *   twist rate     (m_i − m̄_i) s^j / ℓ̄_i,
 * with ℓ̄_i = (l̄^{i−1} + l̄^i)/2 and s^j the edge's section scale (section coordinates scale with
 * s, so curvature and twist act multiplied by s). The two end vertices carry no curvature or twist
 * (their only edge's axial strain). The maximum over the section is taken on its boundary samples
 * (cs_section_max_von_mises; σ_v² is subharmonic, so the maximum lies on the boundary).
 *
 * Derivatives: vector-Jacobian products Σ_v w_v ∂σ_v/∂x and Σ_v w_v ∂σ_v/∂p with per-vertex weights
 * w (all that a smoothed maximum such as the p-norm of cshell/design_terms.h needs), exact where the
 * frames were last updated (like the energy's gradient). The stress is only piecewise smooth: the
 * section's maximum switches between boundary samples (the derivative is that of the maximizing
 * sample), and an edge with zero strain sits on the kink of |·| (its stress gets the gradient 0, a
 * one-sided choice; for a p-norm with p > 1 a zero vertex stress carries weight 0 anyway, where the
 * p-norm is differentiable). */
#ifndef CSHELL_STRESS_H
#define CSHELL_STRESS_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/rod.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Material of an edge (or of every edge of a segment) for stress evaluation. */
typedef struct cs_stress_material {
    const cs_section *section; /* cross-section at section scale 1 (not owned; must outlive the call) */
    double youngs;             /* Young's modulus E (Pa) */
    double shear;              /* shear modulus G (Pa) */
} cs_stress_material;

/* Von Mises stress (Pa) at every vertex of rod state x, the rod's stored frames (exact where they
 * were last updated): edge_materials has one entry per edge; per_vertex (optional, nv entries)
 * and max (optional) receive the values. CS_ERR_INVALID for NULL or invalid materials,
 * CS_ERR_NUMERIC for degenerate geometry or a non-finite stress. */
cs_status cs_rod_von_mises(const cs_rod *rod, const double *x, const cs_stress_material *edge_materials,
                           double *per_vertex, double *max, cs_error *err);

/* gx += Σ_v w_v ∂σ_v/∂x (cs_rod_nvars entries) and gp += Σ_v w_v ∂σ_v/∂p (cs_rod_nparams entries, the
 * layout of cs_rod_params_get) of cs_rod_von_mises at x, w one weight per vertex (vertices with w_v = 0
 * are skipped); gx or gp may be NULL. Same statuses as cs_rod_von_mises, and CS_ERR_INVALID for a NULL
 * or non-finite w. */
cs_status cs_rod_von_mises_vjp(const cs_rod *rod, const double *x, const cs_stress_material *edge_materials,
                               const double *w, double *gx, double *gp, cs_error *err);

/* Von Mises stress of the linkage state q (accepted frames; any mode), through cs_rod_von_mises on
 * every segment. materials: nsegments entries (each for all of that segment's edges).
 * per_vertex (optional): the vertex stresses (Pa) segment by segment, each segment's rod
 * vertices in rod order (cs_rod_nvertices of cs_linkage_segment_rod entries each, the joint
 * edges' vertices included). max (optional): their maximum. */
cs_status cs_linkage_von_mises(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                               double *per_vertex, double *max, cs_error *err);
/* Number of entries of per_vertex: Σ over segments of the rod's vertex count. */
int64_t cs_linkage_von_mises_count(const cs_linkage *lk);
/* The derivatives of cs_linkage_von_mises at an accepted q (ω = 0, else CS_ERR_INVALID) with weights w
 * (cs_linkage_von_mises_count entries, in its order): gq = Σ_v w_v dσ_v/dq (cs_linkage_nvars entries, in
 * q's mode: the joint variables through the joint maps, ᾱ through the average-angle variables) and
 * gp = Σ_v w_v ∂σ_v/∂p (cs_linkage_nparams entries, layout of cs_linkage_params_get); both overwritten,
 * either may be NULL. */
cs_status cs_linkage_von_mises_vjp(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                                   const double *w, double *gq, double *gp, cs_error *err);

/* Utilization σ / σ_yield of a linkage state from its vertex stresses per_vertex (cs_linkage_von_mises
 * order) and the yield stress of every segment (nsegments, Pa; NAN or <= 0 = none): rod_util (nrods,
 * optional) the largest over each rod's vertices (NAN for a rod without yield stress), vertex_util
 * (optional, cs_linkage_von_mises_count) per vertex (0 where there is none). Returns the largest
 * utilization (NAN when no segment has a yield stress). */
double cs_linkage_utilization(const cs_linkage *lk, const double *per_vertex, const double *yield, double *rod_util,
                              double *vertex_util);

#ifdef __cplusplus
}
#endif
#endif
