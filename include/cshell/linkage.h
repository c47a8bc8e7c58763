/* cshell — a linkage: discrete elastic rods joined at single-axis rotational joints
 * (thesis §2.2; Panetta et al. 2019, "X-Shells"; docs/equations.md "Rotational
 * joints", "Average opening angle").
 *
 * Design note. Rods are cut at the joints into segments; each segment is its own cs_rod with
 * N edges whose first and last edges are joint edges centred on the joints (half an edge sticks
 * out past the joint), so a rod passing through a joint has two segments overlapping on that
 * joint edge, whose stretching stiffness and mass are halved in both. A free rod end (joint -1)
 * ends at an explicit point instead. Rest shapes: the two segments of a rod at a joint share
 * one rest joint edge, as long as the smaller of their natural edge lengths (thesis §3.3); the
 * rest of each centreline is shared evenly by its inner edges (arc length); d2 lies on the
 * joint normals at rest (a uniform rest twist takes one end's normal to the other's).
 * A rod is closed (a ring) when its last segment's joint_end is its first segment's joint_start:
 * that joint is then like any other joint of the rod (shared rest joint edge, the rest curvature
 * across it from the two segments' edges), so no special case exists past the chain check; a
 * closed rod needs at least two segments, and a chain that returns to a joint in its middle is a
 * rod passing a joint twice (refused).
 *
 * Reduced variables q (the state Newton sees), in this order:
 *   joint j (9 each, at 9 j): p (3, position), ω (3, rotation vector), α (opening angle from
 *     rod A's to rod B's tangent about the normal, in (0, π) initially), ℓ_A, ℓ_B (joint-edge lengths);
 *   segment s (at var_offset from cs_linkage_segment()): its rod variables that no joint
 *     controls (all but the joint edges' vertices and θ), vertices first (3 each, in order),
 *     then material angles θ (in order).
 * Rod A of a joint belongs to family 0 of the bipartite rod graph, rod B to family 1.
 * The joint map (see src/linkage/joint.h) puts the two vertices of each joint edge at
 * p ∓ ℓ t / 2 and its material director d2 on the joint normal.
 *
 * Rotations are re-based after every accepted state (cs_linkage_set_state, the model's accept):
 * ω is folded into the joint's stored frame and set to 0, and every segment's reference frames
 * are transported to the new state. Energy is exact anywhere; gradient and Hessian are exact
 * at accepted states (ω = 0, frames updated there), which is where Newton evaluates them.
 *
 * Average-angle mode (Appendix A.1): for the n actuated joints the opening angles are replaced
 * by (a_0 … a_{n-2}, ᾱ): α_0 = a_0 + ᾱ, α_k = a_k − a_{k−1} + ᾱ, α_{n−1} = −a_{n−2} + ᾱ.
 * a_k takes the α slot of the k-th actuated joint (k < n−1) and ᾱ the α slot of the last one,
 * so the number of variables does not change; ᾱ is the mean opening angle and is fixed in the
 * default mask, and the torque is τ = ∂E/∂ᾱ. The Hessian keeps O(n) extra non-zeros.
 *
 * Evaluation uses scratch held by the linkage: one linkage must not be used from two threads.
 *
 * Parallel assembly. With threads > 1 (cs_linkage_def.threads, cs_linkage_set_threads) the
 * energy, gradient and Hessian values are assembled by an OpenMP team: every segment's rod terms,
 * joint-map pull-backs and dense joint blocks are computed on any thread into the segment's own
 * scratch, then added into the global gradient and matrix in segment order on the calling
 * thread, so the results are bitwise the same for every thread count. The team is at most
 * omp_get_max_threads() (OMP_NUM_THREADS; 1 on the kit's design threads, src/kit/parallel.c). */
#ifndef CSHELL_LINKAGE_H
#define CSHELL_LINKAGE_H

#include "cshell/base.h"
#include "cshell/newton.h"
#include "cshell/rod.h"
#include "cshell/sparse.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One segment of a rod, between two joints or between a joint and a free end. */
typedef struct cs_linkage_segment_def {
    int64_t joint_start, joint_end;     /* joint indices, or -1 for a free rod end */
    double free_start[3], free_end[3];  /* end point (m) used where the joint is -1 */
    int64_t npoints;                    /* rest polyline points (>= 2), 0 = straight chord */
    const double *points;               /* 3 npoints: rest centreline from the start point to the
                                           end point (joint positions or free points, matched to
                                           1e-6 of its length), resampled by arc length; copied */
    cs_rod_edge_props props;            /* properties of every edge (section scale 1) */
    const cs_rod_edge_props *edge_props; /* optional per-edge properties (edges_per_segment entries),
                                           overrides props; copied */
    int64_t rod;                        /* rod id: segments of one rod are consecutive, chained
                                           (joint_end of one = joint_start of the next; closed
                                           when the last one's joint_end is the first's joint_start) */
    double extent_below, extent_above;  /* the section's extent below and above the centreline along
                                           d2 (m, >= 0), for stacking when joint_offsets is NULL:
                                           rod A of a joint lies on top of rod B, their faces touching
                                           on the joint plane (offsets +extent_below of A, −extent_above
                                           of B); default 0 = both through the joint point */
} cs_linkage_segment_def;

/* Rest state of the segment rods. */
typedef enum cs_linkage_rest {
    CS_LINKAGE_REST_FLAT = 0,    /* the given layout (rest polylines, joint edges, stacking) is
                                    stress-free: what C-shell designs are built as */
    CS_LINKAGE_REST_STRAIGHT = 1 /* every segment rod is straight and untwisted at rest (zero rest
                                    curvature and twist), with rest lengths from its length L_s
                                    (segment_rest_lengths, or the layout's arc length): what X-shells
                                    of straight strips are, pre-stressed where they kink at joints */
} cs_linkage_rest;

/* How to build a linkage. */
typedef struct cs_linkage_def {
    int64_t njoints;
    const double *joint_positions;   /* 3 njoints (m) */
    const double *joint_normals;     /* optional 3 njoints (normalized here); NULL = +z */
    const double *joint_offsets;     /* optional 2 njoints: stacking offsets of rod A and rod B of each
                                        joint along its normal (m), e.g. (+h_A/2, −h_B/2) for rod A on
                                        top of rod B as in the real assembly; NULL = from the segments'
                                        section extents (0 by default). Rest shapes include them. */
    cs_linkage_rest rest;            /* rest state, default CS_LINKAGE_REST_FLAT */
    const double *segment_rest_lengths; /* optional nsegments (m), CS_LINKAGE_REST_STRAIGHT only: the
                                        rest length L_s of every segment (e.g. from
                                        cs_linkage_rest_length_solve); NULL = its rest curve's length */
    int64_t nsegments;
    const cs_linkage_segment_def *segments;
    int64_t edges_per_segment;       /* N edges per segment, default 10, at least 5 */
    int64_t pin_joint;               /* joint whose p and ω are fixed in the mask (rigid motion); default -1 = none */
    bool average_angle;              /* average-angle variables (header note); default false */
    int64_t nactuated;               /* actuated joints, in this order; 0 = all joints (default) */
    const int64_t *actuated;
    int threads;                     /* assembly threads (header note "Parallel assembly"); default 1,
                                        0 = 1 */
} cs_linkage_def;

/* Defaults: empty linkage, N = 10, no pin, plain opening angles, one assembly thread. */
cs_linkage_def cs_linkage_def_default(void);
/* Defaults of a segment: joints -1, straight chord, zero props (must be set), rod 0. */
cs_linkage_segment_def cs_linkage_segment_def_default(void);

typedef struct cs_linkage cs_linkage;

/* Validate the definition (joint indices, chains, two rods per joint from different families,
 * bipartite rod graph, lengths, N >= 5, finite input), build the segments and the initial
 * state (joints at their positions, rest shapes elsewhere). */
cs_linkage *cs_linkage_create(const cs_linkage_def *def, cs_error *err);
/* Free a linkage and null the pointer. */
void cs_linkage_destroy(cs_linkage **lk);

/* Set the assembly threads (>= 1, else CS_ERR_INVALID; header note "Parallel assembly"). */
cs_status cs_linkage_set_threads(cs_linkage *lk, int threads, cs_error *err);
/* The assembly threads asked for (the team may be smaller: header note). */
int cs_linkage_threads(const cs_linkage *lk);

/* Sizes. */
int64_t cs_linkage_njoints(const cs_linkage *lk);
int64_t cs_linkage_nsegments(const cs_linkage *lk);
int64_t cs_linkage_nrods(const cs_linkage *lk);
int64_t cs_linkage_nvars(const cs_linkage *lk);
/* Index of joint j's first variable (its p); add CS_LINKAGE_ALPHA etc. (CS_ASSERT: 0 <= j < njoints). */
int64_t cs_linkage_joint_var(const cs_linkage *lk, int64_t joint);
/* The joint positions of state q (nvars) into p (3 per joint, m). */
void cs_linkage_joint_positions(const cs_linkage *lk, const double *q, double *p);
enum { CS_LINKAGE_P = 0, CS_LINKAGE_OMEGA = 3, CS_LINKAGE_ALPHA = 6, CS_LINKAGE_LEN_A = 7, CS_LINKAGE_LEN_B = 8 };

/* Topology and layout of one segment. */
typedef struct cs_linkage_segment_info {
    int64_t joint_start, joint_end; /* -1 for a free end */
    int64_t rod;                    /* rod index (0 .. nrods-1, in order of first appearance) */
    int family;                     /* 0 (rod A at its joints) or 1 (rod B) */
    int64_t var_offset, nvars;      /* its own variables in q */
} cs_linkage_segment_info;
/* Segment seg's topology (CS_ASSERT: 0 <= seg < nsegments, here and in the segment accessors below). */
void cs_linkage_segment(const cs_linkage *lk, int64_t seg, cs_linkage_segment_info *info);
/* The segment's rod (rest quantities, frames of the accepted state); owned by the linkage. */
const cs_rod *cs_linkage_segment_rod(const cs_linkage *lk, int64_t seg);
/* Full rod state of the segment at the accepted state (cs_rod_nvars entries, owned). */
const double *cs_linkage_segment_state(const cs_linkage *lk, int64_t seg);

/* The accepted state q (nvars entries, owned by the linkage). */
const double *cs_linkage_state(const cs_linkage *lk);
/* Accept q as the new state (in/out): fold every ω into its joint frame (ω ← 0 in q) and
 * transport every segment's frames to the new rod states. Valid for a q near the accepted
 * state (a Newton step); fails on degenerate geometry. */
cs_status cs_linkage_set_state(cs_linkage *lk, double *q, cs_error *err);
/* Full rod state x (cs_rod_nvars) of segment seg at q with the stored frames; false when degenerate. */
bool cs_linkage_rod_state(cs_linkage *lk, const double *q, int64_t seg, double *x);
/* Tangents of rods A and B and the normal of joint j at q (any ω). */
void cs_linkage_joint_frame(const cs_linkage *lk, const double *q, int64_t joint, double t_a[3],
                            double t_b[3], double n[3]);
/* Opening angle of every joint at q (njoints entries), in either mode. */
void cs_linkage_opening_angles(const cs_linkage *lk, const double *q, double *alpha);

/* Stacking offsets of rod A and rod B at joint j along its normal (m; cs_linkage_def.joint_offsets). */
void cs_linkage_joint_offsets(const cs_linkage *lk, int64_t joint, double offsets[2]);

/* Average-angle mode: index of ᾱ in q, or -1 in plain mode. */
int64_t cs_linkage_average_angle_index(const cs_linkage *lk);

/* Attract every joint position to a target (3 per joint; NULL = the current accepted positions)
 * with E_attr = ½ k Σ |p_j − p̂_j|², k = weight · Y V0 / l0² (Y V0 = Σ EA l̄, l0 = the targets'
 * bounding-box diagonal; thesis §3.4 and Appendix A.2 use weight 1e-5). An alternative to pinning
 * a joint for removing rigid motion; included in energy, gradient, Hessian (and hence in deployment
 * energies and torques). The attraction resists every motion of the joints away from the targets,
 * in-plane opening included, so it suits states near the targets (e.g. a target shape); for a
 * deployment from flat, pinning a joint is the unbiased choice. weight 0 = off. */
cs_status cs_linkage_set_attraction(cs_linkage *lk, double weight, const double *targets, cs_error *err);
/* Y V0 = Σ EA l̄ over the rod edges (J): the energy scale of a unit strain of the whole linkage. */
double cs_linkage_stiffness_volume(const cs_linkage *lk);
/* An external potential of the joint positions (e.g. the attraction to a target surface that removes
 * the rigid motion of a deployed state, thesis §3.4): eval gets the 3 njoints joint positions and
 * returns the energy (J), and when grad / hess are not NULL adds its gradient (3 njoints) and sets
 * the 3 x 3 Hessian block of every joint (9 njoints, row-major; couplings between joints are not
 * supported). It is part of the linkage's energy, gradient and Hessian (hence of every solve and
 * deployment) while set. */
typedef struct cs_joint_potential {
    void *ctx;
    cs_status (*eval)(void *ctx, const double *joints, double *energy, double *grad, double *hess, cs_error *err);
} cs_joint_potential;
/* Set (or, with NULL, remove) the joint potential; borrowed, it must outlive its use. */
cs_status cs_linkage_set_joint_potential(cs_linkage *lk, const cs_joint_potential *pot, cs_error *err);

/* Saved accepted state of a linkage with everything its derivatives depend on (joint frames,
 * reference frames and twists): restoring it undoes every accepted step since, exactly. */
typedef struct cs_linkage_snapshot cs_linkage_snapshot;
/* A snapshot of lk's current accepted state. */
cs_linkage_snapshot *cs_linkage_snapshot_create(const cs_linkage *lk, cs_error *err);
/* Save lk's current accepted state into snap (made for this linkage). */
void cs_linkage_snapshot_save(cs_linkage_snapshot *snap, const cs_linkage *lk);
/* Restore it (the state, cs_linkage_state, is the saved one again). */
void cs_linkage_snapshot_restore(const cs_linkage_snapshot *snap, cs_linkage *lk);
/* Free and null. */
void cs_linkage_snapshot_destroy(cs_linkage_snapshot **snap);
/* The saved state as numbers (*size doubles, owned by snap): to store it in a checkpoint file. */
const double *cs_linkage_snapshot_data(const cs_linkage_snapshot *snap, int64_t *size);
/* Replace the saved state by data (size doubles from cs_linkage_snapshot_data of a snapshot of a
 * linkage built the same way); CS_ERR_INVALID for another size or non-finite data. */
cs_status cs_linkage_snapshot_set_data(cs_linkage_snapshot *snap, const double *data, int64_t size, cs_error *err);

/* Energy at q: the segment rod energies (stored frames; +inf when degenerate) plus the joint
 * attraction when set (cs_linkage_set_attraction) and the joint potential when set. */
double cs_linkage_energy(cs_linkage *lk, const double *q, cs_rod_energy_terms *terms);
/* Gradient ∂E/∂q at an accepted q (ω = 0, else CS_ERR_INVALID). */
cs_status cs_linkage_gradient(cs_linkage *lk, const double *q, double *g, cs_error *err);
/* New matrix with the Hessian pattern (built once at creation; the caller owns the copy). */
cs_sparse *cs_linkage_hessian_pattern(const cs_linkage *lk, cs_error *err);
/* Hessian at an accepted q into h (values overwritten; pattern from cs_linkage_hessian_pattern). */
cs_status cs_linkage_hessian(cs_linkage *lk, const double *q, cs_sparse *h, cs_error *err);
/* Second directional derivative of the gradient, out = D³E(q)[d, d] (nvars), at the accepted
 * state q (cs_linkage_state) with gradient g (NULL: computed): central differences
 * (g(q + εd) + g(q − εd) − 2 g(q)) / ε² of gradients at accepted points, ε = min(1, 10⁻³ ℓ̄ /
 * max |d| over position variables), ℓ̄ the mean rest edge length. Each point's gradient is in its
 * own chart (re-based rotations, transported frames); the charts' differences add terms
 * proportional to the free part of H d and to g, which both vanish for the tangent of an
 * equilibrium path at an equilibrium (its use in cs_linkage_deploy). The linkage is left
 * exactly at q (frames included). */
cs_status cs_linkage_gradient_curvature(cs_linkage *lk, const double *q, const double *g, const double *d,
                                        double *out, cs_error *err);
/* Torque τ = ∂E/∂ᾱ at an accepted q (average-angle mode only). */
cs_status cs_linkage_torque(cs_linkage *lk, const double *q, double *tau, cs_error *err);

/* Rest parameters p of the linkage: the rod parameters of every segment in segment order, each
 * segment's block in the layout of cs_rod_params_get (rest lengths, rest curvatures, rest twists,
 * section scales; the same per-segment blocks as cs_design_rest_params). The two segments of a rod
 * that overlap on a joint edge each hold its rest length. The joint attraction's stiffness
 * (cs_linkage_set_attraction) is a constant fixed when set; the derivatives below do not include it. */
int64_t cs_linkage_nparams(const cs_linkage *lk);
/* Offset of segment seg's block in p. */
int64_t cs_linkage_param_offset(const cs_linkage *lk, int64_t seg);
/* Copy p (cs_linkage_nparams entries). */
void cs_linkage_params_get(const cs_linkage *lk, double *p);
/* Replace p: every segment validated first (positive lengths and scales, finite values), then
 * applied, so a refused p changes nothing (CS_ERR_INVALID naming the segment). */
cs_status cs_linkage_params_set(cs_linkage *lk, const double *p, cs_error *err);
/* gp = ∂E/∂p at q with the stored frames (nparams entries; any mode). */
cs_status cs_linkage_param_gradient(cs_linkage *lk, const double *q, double *gp, cs_error *err);
/* out = (∂²E/∂p²) dp at q with the stored frames (nparams entries, overwritten; any mode). */
cs_status cs_linkage_param_hvp(cs_linkage *lk, const double *q, const double *dp, double *out, cs_error *err);
/* out_q = (∂²E/∂q∂p) dp at an accepted q: the change of the gradient cs_linkage_gradient for a
 * change dp of the rest parameters (nvars entries, overwritten). */
cs_status cs_linkage_mixed_jvp(cs_linkage *lk, const double *q, const double *dp, double *out_q, cs_error *err);
/* out_p = (∂²E/∂q∂p)ᵀ w at an accepted q (the adjoint product; nparams entries, overwritten). */
cs_status cs_linkage_mixed_vjp(cs_linkage *lk, const double *q, const double *w, double *out_p, cs_error *err);

/* Rest state (cs_linkage_def.rest). */
cs_linkage_rest cs_linkage_rest_state(const cs_linkage *lk);
/* Segment rest lengths L_s (nsegments entries; straight rest state only, else CS_ERR_INVALID). */
cs_status cs_linkage_segment_rest_lengths(const cs_linkage *lk, double *L, cs_error *err);
/* Replace them (straight rest state only): every edge's rest length follows (cs_linkage_def.rest);
 * CS_ERR_INVALID, nothing changed, when an edge would not have a positive length. */
cs_status cs_linkage_set_segment_rest_lengths(cs_linkage *lk, const double *L, cs_error *err);

/* gL = ∂E/∂L at q (nsegments entries; straight rest state only): the energy's change with the
 * segment rest lengths through the map to the edges' rest lengths, at fixed q and frames. */
cs_status cs_linkage_segment_length_gradient(cs_linkage *lk, const double *q, double *gL, cs_error *err);

/* Options of the rest-length solve. */
typedef struct cs_rest_length_def {
    int max_iterations;   /* Newton iterations on the segment lengths; default 30 */
    double gtol_rel;      /* stop when |∂f/∂L| <= gtol_rel |∂f/∂L| at the start ...; default 1e-9 */
    double gtol_abs;      /* ... or |∂f/∂L| <= gtol_abs (N); default 1e-14 */
    double energy_tol;    /* ... or the Newton step predicts a decrease below energy_tol |f|; default 1e-14 */
    cs_newton_def newton; /* the held equilibrium solves; default cs_newton_def_default(), 200 iterations */
    bool verbose;         /* one line per iteration on stderr; default false */
} cs_rest_length_def;
/* Defaults (documented per field). */
cs_rest_length_def cs_rest_length_def_default(void);

/* What a rest-length solve did. */
typedef struct cs_rest_length_report {
    cs_status status;        /* CS_OK, CS_NOT_CONVERGED, CS_STALLED or the equilibrium's failure */
    int iterations;          /* Newton iterations on L */
    int newton_iterations;   /* iterations of all held equilibrium solves */
    double energy0, energy;  /* held equilibrium energy before and after (J) */
    double grad_norm0, grad_norm; /* |∂f/∂L| before and after (N) */
    double seconds;
} cs_rest_length_report;

/* Straight rest state only: choose the segment rest lengths L that minimize the energy of the
 * assembled state with every joint position and free rod end held at its place (and the linkage's
 * own fixed variables), f(L) = min_q E(q, L), as X-shell tools do before deploying (Panetta et al.
 * 2019); Newton's method on L with the exact reduced Hessian (src/linkage/rest_length.c). The
 * linkage is left at the held equilibrium of the solution (its new start state). def NULL = defaults. */
cs_status cs_linkage_rest_length_solve(cs_linkage *lk, const cs_rest_length_def *def, cs_rest_length_report *rep,
                                       cs_error *err);

/* Fixed-variable mask for cs_newton (nvars, owned): the pinned joint's p and ω and, in
 * average-angle mode, ᾱ. */
const bool *cs_linkage_fixed(const cs_linkage *lk);
/* Change one entry of the fixed mask. */
cs_status cs_linkage_set_fixed(cs_linkage *lk, int64_t var, bool fixed, cs_error *err);

/* The model for cs_newton: energy, gradient, Hessian, pattern, accept (= cs_linkage_set_state)
 * and a retraction of trial points (every non-joint edge back to its first-order length by one
 * Gauss-Newton projection of the vertex positions: a straight Newton step lengthens every edge
 * it turns, and the stiff stretching would make the next iteration undo it); valid while the
 * linkage lives. Its variables are q, but with tilted sliding planes in the loads their joints'
 * positions are charts re-based at every accepted state (cshell/linkage_loads.h): x = q at the
 * accepted state, so start a solve from cs_linkage_state. */
cs_model cs_linkage_model(cs_linkage *lk);

#ifdef __cplusplus
}
#endif
#endif
