/* cshell — the C-shell design representation: planar joints, spline rods and their flat
 * linkage (thesis §3.3, Appendix A.4; docs/equations.md "C-shell representation").
 *
 * Design note. A design has nnodes planar nodes c_j ∈ R² and ncurves curves, each a sequence
 * of nodes. A node on two curves is a joint of the linkage; a node on one curve must be one of
 * its ends and is then a free rod end. Consecutive nodes of a curve bound a segment; each
 * segment gets k interior control points at chord fractions i/(k+1) (i = 1..k), displaced
 * along the chord's left normal n = ẑ × (c_b - c_a)/|c_b - c_a| by scalar offsets c⊥ (m):
 *   x_i = c_a + i/(k+1) (c_b - c_a) + c⊥_i n.
 * Design variables (cs_design_nvars):
 *   q = [c_0 (x, y), …, c_{nnodes-1} | c⊥ of segment 0 (k), segment 1 (k), …]
 * segments numbered curve by curve along each curve (the order of the linkage segments).
 *
 * A closed curve runs through c_{n_0} … c_{n_{m−1}} and back to c_{n_0}: m segments (the closing one
 * last), its spline periodic (C² at n_0 as at every node), its segments' linkage rods a closed rod.
 *
 * Each curve is one natural cubic spline through its nodes and control points (knots at
 * normalized chord length), reparameterized to constant speed (Appendix A.4): every
 * iteration samples `refine_samples` refinement points per original interval (uniform in the
 * current parameter, the interpolation points kept) and refits with chord-length knots.
 * Each segment is then sampled at N·oversample + 1 points uniform in the final parameter
 * between its two nodes' knots (arc length, up to the speed deviation): the rest polyline
 * of the linkage segment, which starts and ends exactly at its nodes. The flat linkage
 * (joint normals +z) therefore rests stress-free: its rest state is its initial state.
 *
 * Derivatives: q ↦ sampled points P (2 per point, per segment in order) is differentiated
 * by hand through the control points, the chord knots, the tridiagonal spline solves and
 * every refinement iteration (the fixed iteration count, the map as implemented; interval
 * indices of the evaluations held fixed: P is piecewise smooth in q). cs_design_jvp gives
 * J dq, cs_design_vjp gives Jᵀ w.
 *
 * Symmetric designs (cs_design_symmetry): q from a smaller vector z of base nodes and base
 * offsets, each node a copy of a base node turned by 2π c / ncopies about a centre, each
 * offset a copy of a base offset (rotations keep the chord's left normal, so offsets copy).
 *
 * Evaluation uses scratch held by the design: one design must not be used from two threads. */
#ifndef CSHELL_DESIGN_H
#define CSHELL_DESIGN_H

#include "cshell/base.h"
#include "cshell/linkage.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One curve (one rod): its nodes in order. */
typedef struct cs_design_curve {
    int64_t nnodes;       /* >= 2 (closed: >= 3) */
    const int64_t *nodes; /* node indices (each at most once per curve); copied */
    bool closed;          /* a closed curve (a ring): one segment more, from the last node back to the
                             first, every node a joint, a periodic spline (header note); default false */
} cs_design_curve;

/* How to build a design. */
typedef struct cs_design_def {
    int64_t nnodes;                /* planar nodes (joints and free ends) */
    int64_t ncurves;
    const cs_design_curve *curves; /* copied */
    int64_t control_points;        /* k interior control points per segment, default 1 (>= 0) */
    int64_t edges_per_segment;     /* N linkage edges per segment, default 10 (>= 5) */
    int64_t oversample;            /* polyline edges per linkage edge, default 1 (>= 1) */
    int64_t refine_samples;        /* refinement points per spline interval, default 16 (>= 1) */
    int64_t refine_iterations;     /* constant-speed refits, default 2 (0 = chord-length spline) */
} cs_design_def;

/* Segments of a curve: nnodes − 1, or nnodes when closed (the closing segment last). */
int64_t cs_design_curve_nsegments(const cs_design_curve *c);

/* Defaults: empty design, k = 1, N = 10, oversample 1, 16 refinement samples, 2 iterations. */
cs_design_def cs_design_def_default(void);

typedef struct cs_design cs_design;

/* Validate the topology (node indices, curve lengths, a node on at most two curves, a node on
 * one curve only at that curve's end (none on a closed curve), every node on a curve) and the options. */
cs_design *cs_design_create(const cs_design_def *def, cs_error *err);
/* Free a design and null the pointer. */
void cs_design_destroy(cs_design **d);

/* Sizes: design variables (2 nnodes + k nsegments), nodes, curves, segments, linkage joints,
 * points per sampled segment (N·oversample + 1), length of P (2 × points × segments). */
int64_t cs_design_nvars(const cs_design *d);
int64_t cs_design_nnodes(const cs_design *d);
int64_t cs_design_ncurves(const cs_design *d);
int64_t cs_design_nsegments(const cs_design *d);
int64_t cs_design_njoints(const cs_design *d);
int64_t cs_design_segment_npoints(const cs_design *d);
int64_t cs_design_nsamples(const cs_design *d);
/* Options the design was built with: N linkage edges per segment, k control points per segment. */
int64_t cs_design_edges_per_segment(const cs_design *d);
int64_t cs_design_control_points(const cs_design *d);
/* Whether curve c is closed (cs_design_curve.closed). */
bool cs_design_curve_closed(const cs_design *d, int64_t curve);
/* Linkage joint of a node (joints numbered in node order), or -1 for a free end. */
int64_t cs_design_node_joint(const cs_design *d, int64_t node);
/* Index in q of the first offset of segment seg. */
int64_t cs_design_offset_index(const cs_design *d, int64_t seg);
/* Curve of a segment and its nodes (start, end). */
void cs_design_segment(const cs_design *d, int64_t seg, int64_t *curve, int64_t *node_start,
                       int64_t *node_end);

/* Sampled rest polylines P (cs_design_nsamples entries: per segment, its points xy in order).
 * CS_ERR_INVALID for a non-finite q, coincident consecutive nodes of a curve (other coincident
 * nodes are not looked for), or a degenerate spline (coincident interpolation points). speed_dev (may be NULL): max over curves of
 * max_t |‖S'(t)‖ / mean ‖S'‖ - 1| of the final constant-speed spline (dense sampling). */
cs_status cs_design_sample(cs_design *d, const double *q, double *P, double *speed_dev, cs_error *err);
/* dP = (∂P/∂q) dq at q. */
cs_status cs_design_jvp(cs_design *d, const double *q, const double *dq, double *dP, cs_error *err);
/* gq = (∂P/∂q)ᵀ w at q (overwritten, nvars entries). */
cs_status cs_design_vjp(cs_design *d, const double *q, const double *w, double *gq, cs_error *err);

/* The flat linkage of a design at q: a cs_linkage_def with its arrays (owned here). */
typedef struct cs_design_linkage {
    cs_linkage_def def;               /* ready for cs_linkage_create; points into the arrays */
    double *joint_positions;          /* 3 njoints, z = 0 */
    cs_linkage_segment_def *segments; /* nsegments, rod = curve index */
    double *points;                   /* 3 × points per segment, z = 0 */
} cs_design_linkage;
/* Fill out (free with cs_design_linkage_free) for edge properties props on every edge;
 * N = edges_per_segment, joint normals NULL (+z), no pin, plain opening angles. */
cs_status cs_design_to_linkage_def(cs_design *d, const double *q, const cs_rod_edge_props *props,
                                   cs_design_linkage *out, cs_error *err);
/* Free the arrays of out and zero it. */
void cs_design_linkage_free(cs_design_linkage *out);

/* ---------------------------------------------------------------------------------- */
/* Rest map (src/design/rest_map.c): q ↦ r = the rest quantities of the flat linkage that
 * cs_linkage_create builds from cs_design_to_linkage_def(d, q, …), as one vector
 *   r = [segment 0 rod parameters | segment 1 … | joint positions (3 per joint, z = 0)]
 * each segment's block in the rod layout of cs_rod_params_get (N = edges_per_segment edges):
 *   [l̄^0..l̄^{N-1} | κ̄_1..κ̄_{N-1} (2 each) | m̄_1..m̄_{N-1} | s^0..s^{N-1}], 5N - 3 entries,
 * at offset (5N - 3)·seg; the joint positions start at (5N - 3)·nsegments. The linkage's
 * resampling is followed step by step (arc-length evaluation on the rest polyline, the joint
 * edge as long as the smaller neighbouring natural edge length, inner edges sharing the rest of
 * the arc evenly); planar rods with +z joint normals have κ̄_i = (2 tan(φ_i/2), 0) (φ_i the signed
 * turning angle about +z), m̄ = 0 and section scales 1 (their derivatives are 0).
 * Smoothness: r is piecewise smooth in q; the derivatives take the active branch of the joint
 * edge's min() (ties: the arriving segment) and hold fixed the polyline piece every arc-length
 * evaluation falls in (as cs_design_jvp does for the spline intervals), so they are one-sided
 * where a branch switches. Every call samples the design (scratch as for cs_design_sample). */
/* Length of r for a design built with this edges_per_segment (N): (5N - 3) nsegments + 3 njoints.
 * The calls below check n against the design's own N (CS_ERR_INVALID on a mismatch). */
int64_t cs_design_rest_nparams(const cs_design *d, int64_t edges_per_segment);
/* r at q (n = cs_design_rest_nparams entries). CS_ERR_INVALID as cs_design_sample, or for a
 * degenerate resampled polyline (zero-length or folded-back edge). */
cs_status cs_design_rest_params(cs_design *d, const double *q, int64_t n, double *out, cs_error *err);
/* dr = (∂r/∂q) dq (n entries). */
cs_status cs_design_rest_jvp(cs_design *d, const double *q, const double *dq, int64_t n, double *dr, cs_error *err);
/* gq = (∂r/∂q)ᵀ w (w: n entries; gq overwritten, cs_design_nvars entries). */
cs_status cs_design_rest_vjp(cs_design *d, const double *q, const double *w, int64_t n, double *gq, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Symmetric reduced designs: q = Q(z). */
typedef struct cs_design_symmetry_def {
    int64_t ncopies;              /* rotation order n >= 1: copy c turns by 2π c / n */
    double centre[2];             /* rotation centre (m) */
    int64_t nbase_nodes, nbase_offsets;
    const int64_t *node_base;     /* nnodes: base node of each design node */
    const int64_t *node_copy;     /* nnodes: copy index c of each design node (0 = base) */
    const int64_t *offset_base;   /* k nsegments: base offset of each design offset */
} cs_design_symmetry_def;

/* Defaults: one copy, centre 0, no tables (must be set). */
cs_design_symmetry_def cs_design_symmetry_def_default(void);

typedef struct cs_design_symmetry cs_design_symmetry;

/* Check the tables against design d (sizes taken from d; tables copied). */
cs_design_symmetry *cs_design_symmetry_create(const cs_design *d, const cs_design_symmetry_def *def,
                                              cs_error *err);
void cs_design_symmetry_destroy(cs_design_symmetry **s);
/* Reduced variables: 2 nbase_nodes + nbase_offsets (z = [base nodes xy | base offsets]). */
int64_t cs_design_symmetry_nvars(const cs_design_symmetry *s);
/* q = Q(z) (affine). */
void cs_design_symmetry_expand(const cs_design_symmetry *s, const double *z, double *q);
/* dq = (∂Q/∂z) dz. */
void cs_design_symmetry_jvp(const cs_design_symmetry *s, const double *dz, double *dq);
/* gz = (∂Q/∂z)ᵀ gq (overwritten). */
void cs_design_symmetry_vjp(const cs_design_symmetry *s, const double *gq, double *gz);
/* z with Q(z) = q for a symmetric q (each base read off its first copy, turned back); for any q,
 * Q(reduce(q)) is its symmetric version. */
void cs_design_symmetry_reduce(const cs_design_symmetry *s, const double *q, double *z);
/* The symmetric version of q: z = reduce(q) (nvars entries) and qs = Q(z) (as many as q); returns
 * max_i |qs_i − q_i|, how far q is from having the symmetry (0 for a symmetric q). */
double cs_design_symmetry_project(const cs_design_symmetry *s, const double *q, double *z, double *qs);
/* Rotation order n, and the number of base nodes (z starts with their 2 coordinates each). */
int64_t cs_design_symmetry_ncopies(const cs_design_symmetry *s);
int64_t cs_design_symmetry_nbase_nodes(const cs_design_symmetry *s);
/* The symmetry of design d at q under turns by 2π/ncopies about centre: node orbits (each node's
 * images within tol, m, of nodes), segment orbits (the image of segment a → b must run from the
 * image of a to that of b) and equal offsets (within tol). CS_ERR_INVALID naming the node or segment
 * that breaks it; a node on the centre, or a segment mapped onto its own reverse, is not supported. */
cs_design_symmetry *cs_design_symmetry_detect(const cs_design *d, const double *q, int64_t ncopies,
                                              const double centre[2], double tol, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
