/* cshell — the target-fitting term of design optimization (thesis §3.5, eq. 3.4), also the
 * small surface attraction that removes rigid motion from the deployed equilibrium (§3.4,
 * eq. 3.1, weight 1e-5 on the energy divided by Y V0).
 *
 * Design note. For the joint positions x_j (j = 0..n−1) of a deployed linkage,
 *   T(x) = w_T / (2 l0²) ( Σ_j Ws_j ‖x_j − P(x_j)‖² + Σ_j Wt_j ‖x_j − x̂_j‖² ),
 * P the closest-point projection onto the target mesh, x̂_j target joint positions, Ws and Wt
 * per-joint weights, non-negative and normalized to sum to one each (so that w_T alone sets
 * the importance of the term), l0 a length (the deployed bounding-box diagonal at the start).
 * Either part may be absent: a target given as another linkage's joints has no mesh, a pure
 * surface target no positions. Each joint's term depends on that joint only, so the Hessian is
 * block diagonal: per joint w_T / l0² (Ws_j H_j + Wt_j I), H_j the exact Hessian of
 * ½‖x − P(x)‖² on the feature of the mesh that P(x_j) lies on (cshell/trimesh.h): n nᵀ on a face,
 * I − e eᵀ on an edge, I at a vertex: projectors, so every block is positive semidefinite (a
 * Newton solver can add them as they are). It jumps where the closest feature changes; T and
 * its gradient are continuous. A target holds its normalized weights and targets; evaluating it
 * allocates nothing and only reads it (one target may serve several threads). The mesh is
 * borrowed and must outlive the target. */
#ifndef CSHELL_TARGET_H
#define CSHELL_TARGET_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/trimesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A target-fitting term for a fixed number of joints. */
typedef struct cs_target cs_target;

/* What a target fits to. */
typedef struct cs_target_def {
    double weight;                  /* w_T ≥ 0; default 1 */
    double length_scale;            /* l0 > 0 (m): the deployed bounding-box diagonal at the start of the
                                       optimization (cs_target_length_scale); default 0, must be set */
    const cs_trimesh *mesh;         /* target surface (borrowed), or NULL: no surface term; default NULL */
    int64_t njoints;                /* number of joints n > 0; default 0, must be set */
    const double *positions;        /* 3 n target joint positions x̂ (m, copied), or NULL: no position term */
    const double *surface_weights;  /* n weights Ws ≥ 0 (copied, normalized to sum 1), or NULL: uniform 1/n;
                                       only with a mesh */
    const double *position_weights; /* n weights Wt ≥ 0 (copied, normalized), or NULL: uniform; only with
                                       positions */
} cs_target_def;

/* Defaults: weight 1, no length scale, no mesh, no positions, no joints, uniform weights. */
cs_target_def cs_target_def_default(void);
/* Check and copy def (at least a mesh or positions; weights finite, non-negative, with a positive
 * sum). CS_ERR_INVALID names the field; NULL on error. */
cs_target *cs_target_create(const cs_target_def *def, cs_error *err);
/* Free a target and null the pointer (accepts a pointer to NULL). */
void cs_target_destroy(cs_target **t);

/* Number of joints. */
int64_t cs_target_njoints(const cs_target *t);
/* The normalized surface weights (n, summing to one), or NULL without a mesh. */
const double *cs_target_surface_weights(const cs_target *t);
/* The normalized position weights (n), or NULL without target positions. */
const double *cs_target_position_weights(const cs_target *t);

/* T at the joint positions joints (3 n) into *value; its gradient (3 n) into grad and each joint's
 * 3×3 Hessian block (row-major, 9 n) into hess_blocks, each overwritten, when not NULL. value
 * may be NULL too. CS_ERR_INVALID when a joint is not finite or beyond 1e150. */
cs_status cs_target_eval(const cs_target *t, const double *joints, double *value, double *grad, double *hess_blocks,
                         cs_error *err);
/* Per joint the distance to the target surface ‖x_j − P(x_j)‖, or without a mesh to the target
 * position ‖x_j − x̂_j‖ (m), into dev (n): for reports (thesis Fig. 3.8 plots them relative
 * to the surface's bounding-box diagonal). */
cs_status cs_target_deviations(const cs_target *t, const double *joints, double *dev, cs_error *err);

/* t as a linkage's joint potential (cshell/linkage.h: energy T, gradient added, Hessian blocks
 * set; ctx is t, borrowed; t must have the linkage's number of joints). With weight 1 and
 * length_scale 1, T is the fitting function F that cs_design_opt_create takes as its target
 * (cshell/design_opt.h scales it itself). */
cs_joint_potential cs_target_joint_potential(const cs_target *t);

/* Length of the bounding-box diagonal of n points (3 n), the usual l0; 0 for n < 1. */
double cs_target_length_scale(const double *points, int64_t n);

#ifdef __cplusplus
}
#endif
#endif
