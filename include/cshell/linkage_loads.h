/* cshell — external loads and sliding supports on a linkage (thesis §5.9 names external loads in
 * the equilibrium as future work; docs/equations.md "Loads on a linkage").
 *
 * Design note. Loads are linear potentials, like the rod scenario's (cshell/rod.h), set on the
 * linkage as one more energy term, scaled by a load factor λ (for load ramps):
 *   forces on rod vertices (point forces, self-weight m_v g with the lumped vertex masses of
 *   cs_rod_lumped_mass, distributed loads w per unit length lumped as w l̄/2 onto each end of
 *   every edge, with the overlapping joint edges of a rod counted once): V = −λ Σ_s f_s · x_s(q),
 *   x_s the segment's rod vertices; the joint maps carry the forces of the joint edges' vertices
 *   to the joints, and their second derivatives contracted with f_s are part of the Hessian (the
 *   load stiffness of forces on the rotating joint edges);
 *   forces F and couples M at joints: V = −λ (F · p + M · ω), ω the joint's rotation vector
 *   from its accepted frame. ω is re-based to 0 after every accepted step, so −M · ω is a
 *   potential in each chart of the rotations: its gradient (the couple's virtual work M · δω) is
 *   exact, so the equilibrium is that of a dead couple M; the Hessian of a dead couple, which
 *   is not symmetric in finite rotations, is left out (zero in this chart);
 *   couples M at rod vertices act on the vertex's edges (half on each of two, all on the end edge
 *   at a free rod end), as the rod problem's point couples (cshell/rod.h, docs/equations.md "Point
 *   couples"): on an edge with tangent t̂ at set time, V = −λ w (|M⊥| φ + (M · t̂) θ), φ the turn
 *   of the edge vector about the fixed axis M⊥ from t̂, θ the edge's material angle. Its gradient
 *   and Hessian are exact (a 6 x 6 block on the edge's two vertices); the work is exact, −M · ω dt,
 *   for rotations about a fixed axis (bending in the plane normal to M⊥, torsion about t̂), and in
 *   general 3D motion this axial couple is conservative by construction where a dead couple is not
 *   (its difference from a dead couple is second order in the edge's rotation); φ is taken in
 *   (−π, π]: an edge may turn by less than a half turn about M⊥ from its direction at set time.
 *   The edges must be free: their vertices and material angles variables of q (not on a joint
 *   edge; a couple at a joint is a joint load);
 *   a constant torque τ on the average opening angle ᾱ (average-angle mode): V = −τ ᾱ, not
 *   scaled by λ: it holds the deployment at its actuation torque while the loads change.
 * A sliding support keeps a joint on a plane through its position with normal n, exactly, for any
 * normal: the fixed mask (cs_linkage_support_mask) holds one coordinate of the joint position p,
 * the slot a of n's largest component, and Newton eliminates it like a pinned joint's. For an
 * axis normal (cs_linkage_sliding_axis) that is the coordinate itself. For any other normal, the
 * joint's position variables are a chart in the support's frame R (cs_linkage_sliding_frame: an
 * orthogonal reflection with column a the unit normal d = ±n/|n|, oriented along +e_a): at the
 * accepted state o, p = o_p + R (x_p − o_p), re-based after every accepted step as the rotation
 * vector ω is, so x = q at every accepted state and slot a of x_p moves p along d only. Over the
 * whole vector this is the linear change of variables q = o + T (x − o), T the identity but for
 * the R blocks, under which the energy is unchanged and g_x = Tᵀ g_q, H_x = Tᵀ H_q T; the
 * three coordinates of a joint position share their rows and columns of the Hessian pattern
 * (checked when the loads are set), so the transformed Hessian has the same pattern, it is
 * formed in place on the assembled values and the symbolic factorization is reused. cs_linkage_model
 * works in these charts (its gradient, Hessian, line-search points, retraction and accept),
 * and so the equilibrium solves, the load ramp and the modes (cs_linkage_modes_lowest, whose
 * vectors come back in q) see the same constrained problem; cs_linkage_energy, _gradient and
 * _hessian stay in q. The joint stays on its plane to round-off (slot a of Δx is 0 and R's other
 * columns are orthogonal to d), and its reaction is the constraint force g_x,a d, the normal
 * component d · g_q of the gradient, as for pinned and fixed supports. Why a chart rather than a
 * stiff penalty ½ k (n · (p − p̂))², which the loads used for tilted planes before: the penalty let
 * the joint leave its plane by reaction / k and either spoiled the conditioning (large k) or the
 * reaction (small k); the fixed mask removes the constraint's variable instead, as for an axis.
 * The planes come in as cs_linkage_loads.sliding (the charts; cs_linkage_analyze sets them from
 * its supports); a tilted plane is its joint's only support. */
#ifndef CSHELL_LINKAGE_LOADS_H
#define CSHELL_LINKAGE_LOADS_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "cshell/stress.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A force and a couple at a joint. */
typedef struct cs_linkage_joint_load {
    int64_t joint;
    double force[3];  /* N, on the joint position p */
    double couple[3]; /* N m, about the joint (through its rotation ω) */
} cs_linkage_joint_load;

/* A point force and a couple at a vertex of a segment's rod (vertex in rod order, joint-edge vertices
 * included for the force; the couple needs a vertex whose edges are free of the joints). */
typedef struct cs_linkage_vertex_load {
    int64_t segment, vertex;
    double force[3];  /* N */
    double couple[3]; /* N m, through the turn of the vertex's edges (design note) */
} cs_linkage_vertex_load;

/* A load per unit rest length on every segment of a rod. */
typedef struct cs_linkage_rod_load {
    int64_t rod;     /* rod index (cs_linkage_segment_info.rod), -1 = every rod */
    double load[3];  /* N/m */
} cs_linkage_rod_load;

/* A sliding support's plane: the chart of joint p when the normal is not an axis (design note). */
typedef struct cs_linkage_sliding {
    int64_t joint;
    double normal[3]; /* normalized here */
} cs_linkage_sliding;

/* The loads of a linkage (every array borrowed and copied by cs_linkage_set_loads). */
typedef struct cs_linkage_loads {
    double gravity[3];   /* m/s², acting on the edges' ρA (cs_rod_edge_props.rhoA); default 0 */
    int64_t njoint;
    const cs_linkage_joint_load *joint;
    int64_t nvertex;
    const cs_linkage_vertex_load *vertex;
    int64_t nrod;
    const cs_linkage_rod_load *rod;
    int64_t nsliding;
    const cs_linkage_sliding *sliding; /* the sliding supports' planes (design note: their mask holds
                                          them, the tilted ones' charts need them here) */
    double hold_torque;  /* τ on ᾱ (N m, average-angle mode only, not scaled by λ); default 0 */
} cs_linkage_loads;

/* No loads. */
cs_linkage_loads cs_linkage_loads_default(void);

/* Set (or, with NULL, remove) the loads, with load factor 1; the rod-vertex couples' reference
 * tangents are the edges' now; the sliding planes' charts (design note) apply from now on.
 * CS_ERR_INVALID (naming the entry) for an index out of range, non-finite values, a zero normal,
 * a second plane at a joint with a tilted one, a couple at a vertex with an edge on a joint edge,
 * or a hold torque without average-angle mode. */
cs_status cs_linkage_set_loads(cs_linkage *lk, const cs_linkage_loads *loads, cs_error *err);
/* The first edge of a couple at that rod vertex that is not free (on a joint edge or touching one:
 * the couple is refused), or -1 when the couple can act there; CS_ASSERT on indices out of range. */
int64_t cs_linkage_vertex_couple_edge(const cs_linkage *lk, int64_t segment, int64_t vertex);
/* The load factor λ that scales every load (not the hold torque nor the sliding supports). */
cs_status cs_linkage_set_load_factor(cs_linkage *lk, double lambda, cs_error *err);
/* The load factor. */
double cs_linkage_load_factor(const cs_linkage *lk);
/* Potential of the loads at q (J; part of cs_linkage_energy). */
double cs_linkage_load_energy(cs_linkage *lk, const double *q);
/* The total applied force at λ = 1 (N): every force, the self-weight and the distributed loads. */
void cs_linkage_load_resultant(const cs_linkage *lk, double force[3]);
/* The axis (0, 1, 2) a sliding support's normal lies along (exactly one non-zero component), else
 * -1: the supports that need no chart (design note). */
int cs_linkage_sliding_axis(const double normal[3]);
/* The slot of the joint position that a sliding support with this (non-zero) normal fixes: the axis
 * of its largest component (the first on ties); direction (optional) receives the unit normal
 * oriented along +that axis, column slot of cs_linkage_sliding_frame (the reaction's direction;
 * that axis exactly for an axis normal). */
int cs_linkage_sliding_slot(const double normal[3], double direction[3]);
/* The frame R (row-major 3 x 3, orthogonal, symmetric) of a sliding support's chart: the
 * Householder reflection that swaps e_slot and the oriented unit normal; the identity for an axis
 * normal. */
void cs_linkage_sliding_frame(const double normal[3], double R[9]);

/* How a joint is supported. */
typedef enum cs_support_kind {
    CS_SUPPORT_FIXED = 0,   /* position and orientation held (p and ω fixed) */
    CS_SUPPORT_PINNED = 1,  /* position held (p fixed), free to rotate */
    CS_SUPPORT_SLIDING = 2  /* on a plane (exact; a tilted one through the chart of cs_linkage_sliding) */
} cs_support_kind;

/* A support at a joint. */
typedef struct cs_linkage_support {
    int64_t joint;
    cs_support_kind kind;
    double normal[3]; /* CS_SUPPORT_SLIDING: the plane's normal */
} cs_linkage_support;

/* How the deployment is held while loaded. */
typedef enum cs_deployment_hold {
    CS_HOLD_LOCKED = 0, /* every joint's opening angle fixed, as built */
    CS_HOLD_TORQUE = 1  /* ᾱ free under the deployed state's actuation torque (cs_linkage_loads.hold_torque) */
} cs_deployment_hold;

/* The fixed-variable mask of supports and hold (nvars entries into fixed, overwritten): p (and ω
 * for CS_SUPPORT_FIXED) of each fixed or pinned joint; with CS_HOLD_LOCKED every opening-angle
 * slot (a_k, ᾱ and the α of joints that are not actuated: every joint's α is then fixed), with
 * CS_HOLD_TORQUE none (the angles move as in the deployment, ᾱ under the hold torque). A sliding
 * support fixes slot cs_linkage_sliding_slot of p: the coordinate along an axis normal, else the
 * normal coordinate of the joint's chart, which needs the plane in the loads (design note).
 * CS_ERR_INVALID for a joint out of range, a zero or non-finite normal, a tilted sliding support
 * with another support at its joint, or CS_HOLD_TORQUE without average-angle variables. */
cs_status cs_linkage_support_mask(const cs_linkage *lk, int64_t nsupports, const cs_linkage_support *supports,
                                  cs_deployment_hold hold, bool *fixed, cs_error *err);

/* Load ramp: the load factor λ grows from the linkage's current one in steps, each
 * step an equilibrium solve from the last stable one, until the lowest eigenvalue of the reduced
 * Hessian (unit-mass metric, cshell/linkage_modes.h) is no longer positive (a bifurcation or a
 * limit point: the critical load), the largest von Mises stress exceeds a limit, or λ reaches
 * lambda_max. A step that fails (the Newton solve meets an indefinite Hessian, does not
 * converge, the eigenvalue crosses or the stress exceeds) is bisected against the last good λ
 * until the bracket is below rel_tol of λ. */
typedef struct cs_load_ramp_def {
    double step;          /* first increment of λ; default 0.25 */
    double growth;        /* the increment grows by this after a good step; default 1.5 */
    double lambda_max;    /* default 100 */
    int max_steps;        /* good steps and bisections together; default 200 */
    double rel_tol;       /* bracket width relative to λ at which the bisection stops; default 1e-4 */
    double stress_limit;  /* Pa; 0 = none (materials needed otherwise) */
    const cs_stress_material *materials; /* nsegments, for stress_limit (borrowed) */
    const bool *fixed;    /* nvars: the supports' eliminated variables (in the charts of the loads'
                             sliding planes); NULL = cs_linkage_fixed */
    cs_newton_def newton; /* default cs_newton_def_default() (stop_on_indefinite is set by the ramp); its
                             cancel hook, asked by the solves and the eigen-solver, stops the ramp
                             (CS_NOT_CONVERGED, the linkage at the last stable state) */
    bool verbose;         /* one line per step on stderr; default false */
} cs_load_ramp_def;

/* Defaults (documented per field). */
cs_load_ramp_def cs_load_ramp_def_default(void);

/* How a ramp ended. */
typedef enum cs_load_ramp_end {
    CS_RAMP_CRITICAL = 0,   /* the lowest eigenvalue crossed zero (buckling or snap-through) */
    CS_RAMP_STRESS = 1,     /* the stress limit was reached */
    CS_RAMP_LAMBDA_MAX = 2, /* λ reached lambda_max, stable throughout */
    CS_RAMP_STEPS = 3       /* max_steps ran out first */
} cs_load_ramp_end;

/* What a ramp found. */
typedef struct cs_load_ramp_report {
    cs_load_ramp_end end;
    double lambda_critical;   /* the end of the bracket that failed (the critical factor within rel_tol);
                                 lambda_max or the last λ for CS_RAMP_LAMBDA_MAX / CS_RAMP_STEPS */
    double lambda_stable;     /* the largest λ solved stable (where the linkage is left) */
    double lowest_eigenvalue; /* at lambda_stable (unit-mass metric) */
    double max_stress;        /* at lambda_stable (Pa; 0 without materials) */
    int steps;                /* good steps and bisections */
    int newton_iterations;
    double seconds;
} cs_load_ramp_report;

/* Ramp the loads of lk (cs_linkage_set_loads) from its current load factor (def NULL = defaults);
 * mode (optional, nvars) receives the lowest eigenvector at lambda_stable (in q: zero on fixed
 * variables, along the planes at the sliding supports): the buckling mode at a critical end. CS_ERR_INVALID without loads or for bad
 * options; a solve's numerical failure at the start is an error, later ones end the bracket. */
cs_status cs_linkage_load_ramp(cs_linkage *lk, const cs_load_ramp_def *def, double *mode, cs_load_ramp_report *rep,
                               cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
