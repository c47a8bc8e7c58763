/* Rotational joint map (Panetta et al. 2019, "X-Shells", §4; thesis §2.2, Fig. 2.6).
 *
 * Design note. A joint has 9 variables v = (p, ω, α, ℓ_A, ℓ_B) and a stored source frame
 * (t_s, n_s), unit and orthogonal; t_s is the bisector of the two rods' tangents. The map is
 *   t_A = R(ω) R_{n_s}(-α/2) t_s,   t_B = R(ω) R_{n_s}(+α/2) t_s,   n = R(ω) n_s,
 * so α is the signed angle from t_A to t_B about n. Every segment end attached to the joint
 * owns one joint edge: edge vector σ ℓ_X t_X (σ = ±1 its direction relative to t_X), end
 * vertices p + o n ∓ σ ℓ_X t_X / 2 (first, second in segment order), and its material angle θ
 * is the one that puts the material director d2 on n. The stacking offset o of the end (thesis
 * §2.2: the two families of a real joint lie on top of each other, "up to the z-offset between
 * the two families of beams") moves the joint edge along the normal: +h_A/2 for rod A above the
 * joint plane, −h_B/2 for rod B below it; o = 0 passes both rods through p.
 *
 * After every accepted step ω is folded into the source frame (csi_joint_fold), so the
 * derivatives (csi_joint_end_derivatives) are only needed at ω = 0, where
 *   ∂(R v)/∂ω = dω × v,   ∂²(R v)[a, b] = ½ (a × (b × v) + b × (a × v)).
 * The energy (csi_joint_end_place) evaluates the map exactly at any ω (Rodrigues). */
#ifndef CS_LINKAGE_JOINT_H
#define CS_LINKAGE_JOINT_H

#include <stdbool.h>
#include <stdint.h>

#include "cshell/rod.h"

/* Offsets of the joint variables. */
enum { CS_JV_P = 0, CS_JV_OMEGA = 3, CS_JV_ALPHA = 6, CS_JV_LEN = 7, CS_JV_N = 9 };

/* Source frame of a joint. */
typedef struct csi_joint {
    double src_t[3]; /* bisector tangent t_s (unit, ⟂ n_s) */
    double src_n[3]; /* normal n_s (unit) */
} csi_joint;

/* One segment end attached to a joint: which rod slot, orientation, and where its
 * controlled rod variables live (the two vertices of its joint edge and that edge's θ). */
typedef struct csi_joint_end {
    int64_t joint;    /* joint index */
    int slot;         /* 0: rod A (family 0), 1: rod B (family 1) */
    double sigma;     /* +1 when the segment runs along t_slot through the joint, -1 against */
    int64_t edge;     /* rod edge index of the joint edge (0 or ne-1) */
    double theta_ref; /* θ of the joint edge at the last accepted state (branch reference) */
    double offset;    /* stacking: the joint edge's offset along the joint normal n (m), e.g. +h/2 for
                         the rod on top; 0 = through the joint point */
} csi_joint_end;

/* Number of rod variables a joint controls per segment end: two vertices and one θ. */
enum { CS_JOINT_END_NX = 7 };

/* Tangents t_A, t_B and normal n at joint variables v (any ω). */
void csi_joint_frame(const csi_joint *j, const double *v, double t[2][3], double n[3]);
/* Fold ω into the source frame (t_s ← R(ω) t_s, n_s ← R(ω) n_s, re-orthonormalized) and set
 * v's ω to 0; the map's value is unchanged. */
void csi_joint_fold(csi_joint *j, double *v);
/* Write the joint edge's two vertices and its θ into the rod state x (θ from the rod's stored
 * reference frame of that edge, on the 2π branch nearest theta_ref). False when the edge is
 * degenerate (ℓ <= 0, tangent opposite to the reference source, non-finite values). */
bool csi_joint_end_place(const csi_joint *j, const double *v, const csi_joint_end *e, const cs_rod *rod,
                        double *x);
/* Rod variable indices of the 7 controlled variables (first vertex 3, second vertex 3, θ). */
void csi_joint_end_indices(const csi_joint_end *e, const cs_rod *rod, int64_t idx[CS_JOINT_END_NX]);
/* Jacobian J[r][u] = ∂x_r/∂v_u of the 7 controlled rod variables at ω = 0 with the rod frames
 * at their sources, and (when w is not NULL) W = Σ_r w_r ∇²x_r (9 x 9, added). */
void csi_joint_end_derivatives(const csi_joint *j, const double *v, const csi_joint_end *e,
                              double J[CS_JOINT_END_NX][CS_JV_N], const double *w,
                              double W[CS_JV_N][CS_JV_N]);

#endif
