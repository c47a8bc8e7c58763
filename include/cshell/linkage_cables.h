/* cshell — cables on a linkage: tension-only elastic strings that actuate a C-shell by shortening
 * (thesis §6.1, "String Actuation"; docs/equations.md "Cables").
 *
 * Design note. A cable joins two attachment points: joint positions p or free rod vertices (both
 * ends on the structure: an intrinsic cable), or one of them and a fixed anchor point in space (an
 * extrinsic cable). With ℓ its span between the two points, L its rest length and EA its axial
 * stiffness (N), its energy is that of a tension-only spring
 *   E = ½ (EA / L) (ℓ − L)²  for ℓ > L,   0 when slack (ℓ <= L),
 * its tension T = EA (ℓ − L) / L (0 when slack), its gradient T ∂ℓ/∂x and its Hessian block on the
 * two points (a, b) [K, −K; −K, K] with K = (EA / L) u uᵀ + (T / ℓ) (I − u uᵀ), u the unit vector
 * from a to b. The energy is C¹ but not C²: the Hessian jumps by (EA / L) u uᵀ where the cable
 * becomes taut. At ℓ = L exactly the taut side's Hessian is used (the one a shortening cable
 * needs: the deployment's tangent at a cable that is just taut, and the stiffness that holds a
 * mechanism there). Newton steps that cross the kink are safe: the energy along any line is
 * convex in ℓ around it and C¹, so the Armijo line search accepts a decrease and the next
 * iteration sees the other side's Hessian; near the solution the active set settles and the
 * convergence is quadratic again.
 * Threaded cables (thesis §6.1: a cable running through eyelets). A cable may run from its first
 * end through via points (joints or free rod vertices, each passed once) to its second end,
 * sliding freely over them: one tension along it, its span the polyline's length
 * ℓ = Σ_k |x_{k+1} − x_k| (x_0 = from, x_1 .. x_m the via points, x_{m+1} = to), and the same
 * energy in ℓ. With u_k the unit vector of piece k and P_k = I − u_k u_kᵀ, ∂ℓ/∂x_k = u_{k−1} − u_k
 * (u_{−1} = u_{m+1} = 0: a via point feels T (u_{k−1} − u_k), the two pieces' equal tensions
 * meeting over it) and the Hessian is (EA / L) ∇ℓ ∇ℓᵀ + T ∇²ℓ, ∇²ℓ the pieces' blocks
 * [P_k, −P_k; −P_k, P_k] / l_k: the first term couples every two points of the cable, and the
 * pattern holds a block for each such pair. Frictionless sliding is the model: the cable's
 * length between two via points is not conserved, only the total. A two-point cable is the
 * straight one above.
 * Cables are one more energy term of the linkage, beside the loads (cshell/linkage_loads.h):
 * their endpoints are position variables of q in both variable modes (joint-edge vertices, which
 * the joint maps control, are refused: attach to the joint), so the term lives in q alone and adds
 * 3 x 3 blocks between its points to the Hessian pattern (rebuilt when cables are set: set
 * them before creating solvers or modes for the linkage).
 * Actuation: every cable's rest length is L_c = (1 − s) L̂_c, L̂_c its given rest length (by
 * default its span at set time, the flat state's for a fresh linkage) and s the shortening, one
 * number for all cables; cs_linkage_deploy_cables (cshell/deploy.h) continues in s. s is
 * part of the linkage's snapshots (cs_linkage_snapshot), so restoring one restores it too. */
#ifndef CSHELL_LINKAGE_CABLES_H
#define CSHELL_LINKAGE_CABLES_H

#include "cshell/base.h"
#include "cshell/linkage.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What a cable end is attached to. */
typedef enum cs_cable_end_kind {
    CS_CABLE_JOINT = 0,  /* a joint's position p */
    CS_CABLE_VERTEX = 1, /* a free vertex of a segment's rod (not on a joint edge) */
    CS_CABLE_ANCHOR = 2  /* a fixed point in space */
} cs_cable_end_kind;

/* One end of a cable. */
typedef struct cs_cable_end {
    cs_cable_end_kind kind;
    int64_t joint;          /* CS_CABLE_JOINT */
    int64_t segment, vertex; /* CS_CABLE_VERTEX (vertex in rod order) */
    double point[3];        /* CS_CABLE_ANCHOR (m) */
} cs_cable_end;

/* A cable: a polyline from, via[0], ..., via[nvia − 1], to. */
typedef struct cs_linkage_cable_def {
    cs_cable_end from, to;  /* at most one anchor without via points (both may be, with) */
    int64_t nvia;           /* points it runs through, sliding freely (joints or free rod vertices); default 0 */
    const cs_cable_end *via; /* nvia (borrowed; copied by cs_linkage_set_cables) */
    double stiffness;       /* axial stiffness EA (N), > 0; default 0 (must be set) */
    double rest_length;     /* L̂ (m), > 0; default NAN = the span at the accepted state when set */
} cs_linkage_cable_def;

/* Defaults: joint 0 to joint 0 (to be set), stiffness 0 (to be set), rest length NAN. */
cs_linkage_cable_def cs_linkage_cable_def_default(void);

/* Set (or, with n = 0, remove) the cables, shortening 0; rebuilds the Hessian pattern. CS_ERR_INVALID
 * naming the cable and its field ("from", "via[k]", "to") for an index out of range, a vertex on a
 * joint edge, two anchors without via points, an anchor as a via point, a point passed twice, a non-positive or
 * non-finite stiffness or rest length, non-finite anchors; nothing is changed then. */
cs_status cs_linkage_set_cables(cs_linkage *lk, int64_t n, const cs_linkage_cable_def *cables, cs_error *err);
/* Number of cables. */
int64_t cs_linkage_ncables(const cs_linkage *lk);
/* The cables as set, rest lengths resolved to L̂ (n entries into out; CS_ASSERT on a short count);
 * their via arrays are the linkage's, valid until the cables are set again. */
void cs_linkage_cables_get(const cs_linkage *lk, int64_t n, cs_linkage_cable_def *out);
/* Set the shortening s, in [0, 1): every rest length becomes (1 − s) L̂ (CS_ERR_INVALID outside). */
cs_status cs_linkage_set_cable_shortening(cs_linkage *lk, double s, cs_error *err);
/* The shortening s. */
double cs_linkage_cable_shortening(const cs_linkage *lk);
/* Current rest lengths L_c = (1 − s) L̂_c (ncables entries, m). */
void cs_linkage_cable_rest_lengths(const cs_linkage *lk, double *L);
/* Spans ℓ_c at q: the lengths of the cables' polylines (ncables entries, m). */
void cs_linkage_cable_spans(const cs_linkage *lk, const double *q, double *span);
/* Tensions T_c = EA (ℓ − L) / L at q, 0 when slack (ncables entries, N). */
void cs_linkage_cable_tensions(const cs_linkage *lk, const double *q, double *tension);
/* The largest tension at q (N; 0 without cables or all slack). */
double cs_linkage_cable_max_tension(const cs_linkage *lk, const double *q);
/* Energy of the cables at q (J; part of cs_linkage_energy). */
double cs_linkage_cable_energy(const cs_linkage *lk, const double *q);
/* ∂E/∂L_c at q for every cable's current rest length (ncables entries, N): −EA (ℓ² − L²) / (2 L²)
 * when taut, else 0. */
void cs_linkage_cable_length_gradient(const cs_linkage *lk, const double *q, double *gL);
/* ∂E/∂s at q (J): Σ_c ∂E/∂L_c · (−L̂_c), the generalized force of the shortening. */
double cs_linkage_cable_shortening_force(const cs_linkage *lk, const double *q);
/* col = ∂²E/∂q∂s at q (nvars entries, overwritten): the mixed column of the continuation in s. */
void cs_linkage_cable_mixed(const cs_linkage *lk, const double *q, double *col);

#ifdef __cplusplus
}
#endif
#endif
