/* cshell — deployment of a linkage by continuation in the average opening angle (thesis §2.2,
 * §3.4, Appendix A.1; docs/equations.md "Deployment").
 *
 * Design note. The linkage must be in average-angle mode: ᾱ (cs_linkage_average_angle_index)
 * is a variable pinned in the fixed mask, so each equilibrium x*(ᾱ) = argmin_x E(x) with ᾱ
 * held is a plain Newton solve. cs_linkage_deploy walks ᾱ from its current value to the
 * target through K evenly spaced output angles, Δ apart (fixed stepping: one step each; adaptive
 * stepping: steps of their own length between them, note "Stepping" below). Each step
 *   1. predicts x_pred = x + (∂x* / ∂ᾱ) Δ, the tangent of the equilibrium path from the implicit
 *      function theorem on ∇_f E(x*(ᾱ), ᾱ) = 0:  ∂x_f* / ∂ᾱ = −H_ff⁻¹ ∂²E/∂x_f∂ᾱ, where the mixed
 *      column is the ᾱ column of the full Hessian of the previous converged solve
 *      (cs_newton_hessian) and H_ff⁻¹ reuses that solve's unshifted factorization
 *      (cs_newton_solve_last). The first step's tangent comes from a solve at the start point.
 *      No prediction is made where the previous state is not stable (no unshifted factor).
 *      The prediction then adds w times the path's second-order term: with u = (∂x* / ∂ᾱ, 1) Δ,
 *      differentiating ∇_f E = 0 twice along the path gives ½ Δ² ∂²x_f* / ∂ᾱ² = −½ H_ff⁻¹ D³E[u, u]_f
 *      (D³E[u, u] by cs_linkage_gradient_curvature, the same factorization). The tangent alone
 *      moves rod vertices along straight lines where the rods turn, and the stretch it creates
 *      dominates the first corrector iterations (nonuniform_linkage.obj: the predicted energy is
 *      6x the equilibrium's; with the term, 0.4% above it). The weight w < 1 keeps a little of that
 *      stretch: at the full second-order point these nearly singular states often have an
 *      indefinite Hessian, which costs the first iteration extra factorizations. The term is
 *      skipped after a step whose corrector needed at most one iteration (it costs about one).
 *      Each corrector stops at |g_f| <= gtol_rel Δ |∂²E/∂x_f∂ᾱ| (the gradient the step would cause
 *      if x stayed): relative to a property of the step, not of the prediction.
 *   2. sets ᾱ ← ᾱ + Δ and corrects with Newton (def->newton; the linkage model's trial points
 *      keep edge lengths to first order, see linkage.h); the last step is then re-solved with
 *      the tighter final tolerance, by the same solver (no second symbolic analysis).
 *   A prediction that leads the corrector nowhere is retried from the converged state, and a
 *   failed step leaves q and the linkage exactly at the last converged state (frames
 *   included: the state is restored from a snapshot, not re-accepted).
 * A flat linkage is a symmetric equilibrium even where it is unstable (it buckles), and a
 * deployment path can lose stability at a bifurcation or fold; which branch it takes there is a
 * choice (branching below):
 *   - eigen (default; docs/equations.md "Modes and branch switching"): every corrector stops at the
 *     first iterate whose reduced Hessian does not factor, or ends there when it converges onto a
 *     saddle — a critical point, where the lowest eigenvalue has changed sign. There the lowest
 *     eigenpair (λ, v) of H_ff v = λ M v (cshell/linkage_modes.h, unit-mass metric) is computed;
 *     with λ < 0 the step pushes along ±v, by the amplitude that minimizes the energy along the
 *     (retracted) line (the pitchfork's E0 + ½ λ a² + E4 a⁴/24), and corrects with negative-curvature
 *     steps towards that side; the next branch_steps − 1 steps correct without stops (the new branch
 *     starts next to the one that lost stability). v is oriented "up": the joints' displacements
 *     along their normals, weighted by the bump's shape, sum to > 0. A non-zero perturbation forces
 *     its side (> 0 up); without one both sides are followed for branch_steps steps and the lower
 *     energy at the last of them is kept (up on a tie within branch_tie), its records reported with
 *     the other side's work counted in the first one (branch = ±1, critical_eigenvalue, other_energy).
 *   - bump: the caller picks the branch with a signed bump (perturbation below). A step that ends
 *     on a saddle (report.stable false) is first redone from the first-order prediction with the
 *     tolerance relative to its first gradient (the second-order prediction and the step's scale
 *     can stop Newton on a branch that has just lost stability, before its negative-curvature
 *     steps leave it). If it still ends on a saddle and the perturbation is non-zero, the bump is
 *     added once more and the step re-corrected (escape from the symmetric saddle), and the step
 *     records escaped = true; with perturbation 0 the deployment stays on the symmetric branch.
 * First buckling (measured with make bench's deploy scenes, 40 steps, forced up; Newton iterations /
 * factorizations): on nonuniform_linkage.obj it costs 194 / 366 of the 329 / 571 of fixed stepping
 * (the critical step 156 / 308, of which 147 iterations, 103 shifted, correct from the saddle at
 * the critical angle to the step's; the next step 38), 98 / 160 of 236 / 362 adaptively;
 * AsymmOverhanging2BumpsArchitecturalScale.obj 175 / 264 of 305 / 454 (steps 18–21: a critical
 * point at 0.815 rad whose push relaxes to the saddle, then the snap-through at 0.935); the 12 x 12
 * RBF lattice of bench/data 255 / 432 of 359 / 579 in two critical steps. The critical eigenvalue
 * of the flat linkages is round-off (−1e-9, −3e-11; the lattice: −0.013, −0.12), the push's
 * amplitude a few 1e-3 of v: the buckled state 0.0067 rad past nonuniform_linkage.obj's critical
 * angle lies at 1.07 v, where the energy along the retracted line is 1000 times the flat state's.
 * Tried and not kept (totals, fixed / adaptive): pushing at the step's angle from the symmetric
 * state there, nonuniform 285 / 306, AsymmOverhang 307 / 462; the same along the curve
 * a v + a² w, w = −½ H⁻¹ D³E[v, v] off v (the last stable state's factorization), 283 / 277 and
 * 297 / 483; fixed stepping walking the branch's steps adaptively from the critical point,
 * nonuniform 233 but AsymmOverhang 479 and another state (its snap-through met one step early);
 * only the critical step walked, nonuniform 249, AsymmOverhang 312, the lattice's two critical
 * steps 548 iterations instead of 255; with the push along that curve, no prediction or a first-
 * order one in the step after the switch: 352 and 283 on nonuniform, against 283. The cost is the
 * corrector's slow walk from the push to the far buckled state (line searches cut its steps to
 * 1/128–1/4 of Newton's), wherever the push starts it (CS_BENCH_STEPS=1 build/cshell_bench).
 * Stepping. With fixed stepping each of the K output angles is one step from the previous (halved
 * only to locate a critical point, above); it is the default. Adaptive stepping walks in solver
 * steps of its own length h (with exact outputs, note "Outputs", clamped so that it lands exactly on
 * each output angle: the K states reported are the same equilibria, to the correctors' tolerance;
 * with interpolated outputs, clamped only to the target): h starts at the
 * output spacing, at most (target − ᾱ0) / 6, doubles after a
 * step whose corrector converged in at most 4 Newton iterations, and a step whose corrector fails
 * within 60 iterations, that stops at a critical point or that jumps (below) is rejected and
 * retried at half the length, down to 1/64 of the first h (there
 * the corrector gets its full budget, to walk through a snap-through). A step that starts on a
 * saddle (after a branch switch) gets the full budget at any length, its descent to the stable
 * branch being the same walk whatever the length; it is redone, once and at the shortest length,
 * only when the energy it releases is blurred by the work's trapezoid rule over the long step
 * (above the floor of note "Limit points" but within its tolerance). Between output angles far
 * apart the path is then followed in a few long steps where it is smooth and in short ones at
 * buckling and snap-through. The up side of a critical mode is judged where the point is located:
 * a 5 x 5 RBF lattice (tests/cli/generate.sh) located earlier by adaptive steps goes up along a
 * mode that ends with its interior down (fixed steps: up). Bump branching always steps as fixed stepping does (its bump and its
 * escapes act once per step, on the states that those steps reach; shorter steps relax the bump away).
 * Outputs. With adaptive stepping the K output states are by default interpolated
 * (CS_DEPLOY_OUTPUT_INTERPOLATED): a solver step from a stable state aims at the target, passing
 * output angles, and the output state at an angle ᾱ = ᾱ0 + s h inside an accepted step from state
 * x0 (ᾱ0) to x1 (ᾱ0 + h) is the cubic Hermite interpolation
 *   x(s) = (2s³ − 3s² + 1) x0 + (s³ − 2s² + s) h x0' + (3s² − 2s³) x1 + (s³ − s²) h x1',
 * x' = ∂x* / ∂ᾱ the path tangents by the predictor's back-solve (the start's is the step's
 * first-order prediction, the end's the same solve there, with the end's factorization), error
 * O(h⁴). The variables are those of x0's chart: ω and the free material angles θ are relative to
 * the frames accepted at x0, and x1, x1' are re-expressed
 * there (joint rotation ω = log(R1 R0ᵀ), its rate through the inverse left Jacobian of SO(3); θ +
 * the angle between the two reference directors transported to the edge, and its rate from the
 * spherical excess of the transport, Bergou et al. 2010 §4). The state is then accepted by the
 * linkage from x0's frames (ω folded, frames transported) and recorded like a solved one (energy,
 * torque, stress, the progress callback's linkage state); its record says interpolated, and the
 * solver goes on from x1. Across a critical point or a jump no state is interpolated: a step past
 * an output angle that stops at a critical point located to its smallest length, or that jumps
 * (limit point, even at its smallest length), or whose end lies farther than 5 % of the predicted
 * move from its prediction (near a fold, where the path turns like √(ᾱ_f − ᾱ) and no cubic follows
 * it; smooth paths: 0.2–1.6 %), or whose end gives no tangent, is redone landing
 * exactly on the output angle (a solved state on the near side), so that the output angles past
 * the critical point are those of the branch switch, solved on the far branch, and those past a
 * jump are interpolated between states of the far branch only; the steps of a branch switch land
 * on their output angles (both sides are compared there). The last state (the target) is always
 * solved and polished. CS_DEPLOY_OUTPUT_EXACT keeps the clamped steps of earlier versions.
 * Measured (README "Performance"): on nonuniform_linkage.obj 219 Newton iterations against 236,
 * the interpolated states within 3e-6 of the layout's size of the exact solves, energies within
 * 2e-5. Interpolation needs the ᾱ column of q: cable actuation, bump branching (fixed stepping)
 * and linkages with tilted sliding supports (their charts) always solve their outputs.
 * Limit points. Where the branch being followed folds back in ᾱ (its lowest eigenvalue reaches 0,
 * thesis §3.4, Fig. 3.20) there is no nearby equilibrium past the fold: the corrector (its line
 * search lengthening shifted steps, or the branch switch at the critical point) lands on another
 * stable branch — the quasi-static snap-through. Along a smooth path the energy change of a step
 * equals the actuation's work ∫τ dᾱ, by the trapezoid rule ½ (τ0 + τ1) h up to −τ'' h³ / 12; a
 * jump releases energy: W − ΔE > limit_tol |W| and > 1e-3 |E| (a branch switch at a pitchfork
 * located within a small step releases far less) marks the step (limit_point, energy_released =
 * W − ΔE). Adaptive stepping first retries shorter a step that looks like a jump, or whose state
 * lies farther from its prediction than a quarter of the predicted move, down to its smallest
 * length: a long smooth step is not mistaken for a jump, a long step over a fold (whose corrector
 * may land on the other branch without meeting an indefinite Hessian) is not missed, and the fold
 * is located to that length. Fixed stepping reports what its steps show (a small release over a
 * long step can go unnoticed).
 * Fold test. At every stable state the lowest eigenvalue λ of H_ff v = λ M v (M the unit-density
 * lumped mass of cshell/linkage_modes.h) is estimated by inverse iteration with the corrector's
 * factorization (y = H_ff⁻¹ M v, λ ≈ yᵀMv / yᵀMy, the Rayleigh quotient at y; warm-started from the
 * last step's vector, at most FOLD_ITERATIONS back-solves until λ changes by less than 1e-4): no
 * extra factorization. Near a fold of the path in ᾱ (a saddle-node: the branch ends where λ reaches
 * 0) λ² falls linearly in ᾱ, λ² ≈ c (ᾱ_f − ᾱ) (the normal form x ≈ ±√(ᾱ_f − ᾱ), λ ∝ x), so two
 * successive estimates with a falling λ predict the fold at ᾱ_f = ᾱ + λ² (ᾱ − ᾱ_p) / (λ_p² − λ²);
 * a fold predicted ahead within three output steps is recorded (fold_angle). The steps do not
 * depend on it: shortening adaptive steps to half the distance to a predicted fold saved 11 % of
 * the iterations deploying lattice_rbf back over its fold (244 against 273) but cost 49 % more on
 * nonuniform_linkage.obj (352 against 236), whose buckling it approached in many short steps; the
 * critical point is located by the halvings above either way.
 * If the final state is unstable the deployment returns CS_NOT_POSDEF (a warning: q is the last,
 * unstable, equilibrium).
 *
 * Stress: the per-step maximum comes from cs_linkage_von_mises (cshell/stress.h).
 *
 * Cable actuation (thesis §6.1; cshell/linkage_cables.h). cs_linkage_deploy_cables continues in the
 * cables' shortening s instead of ᾱ: every cable's rest length is (1 − s) L̂, and s walks from the
 * linkage's current shortening to the target through the K output values, with ᾱ free (it must not be fixed in the mask: the cables' tension opens the
 * linkage, the average angle is a result). Everything above holds with t = s in place of ᾱ: the
 * tangent −H_ff⁻¹ ∂²E/∂x_f∂s (the mixed column from cs_linkage_cable_mixed, since s is not a
 * variable of q), the step's scale, the branch switching, the adaptive steps and the limit points
 * (the actuation's work ∫ (∂E/∂s) ds); only the second-order term of the prediction is left out
 * (cs_linkage_gradient_curvature differentiates along directions of q). The records are those of
 * the angle (their ᾱ the reached average angle, their torque ∂E/∂ᾱ at a free ᾱ: zero to the
 * corrector's tolerance; the fold test's lowest eigenvalue, but no fold_angle); the progress callback sees the linkage at the step's state, so it reads
 * the cables there (cs_linkage_cable_shortening, cs_linkage_cable_shortening_force and
 * cs_linkage_cable_tensions at cs_linkage_state). Rigid motion is removed as for ᾱ (a pinned joint
 * or the attraction). The angle's definition and records keep their layout (bindings mirror it). */
#ifndef CSHELL_DEPLOY_H
#define CSHELL_DEPLOY_H

#include "cshell/base.h"
#include "cshell/eigen.h"
#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "cshell/rod.h"
#include "cshell/section.h"
#include "cshell/stress.h"

#ifdef __cplusplus
extern "C" {
#endif

struct cs_deploy_step;
/* Progress callback: called after every step with its 0-based index, K and its record;
 * return false to stop the deployment (status CS_NOT_CONVERGED, "stopped by callback"). */
typedef bool (*cs_deploy_progress)(void *ctx, int step, int nsteps, const struct cs_deploy_step *rec);

/* How a deployment leaves a symmetric or unstable state (header note). */
typedef enum cs_deploy_branching {
    CS_DEPLOY_BRANCH_EIGEN = 0, /* along the critical eigenvector of the reduced Hessian, both sides tried */
    CS_DEPLOY_BRANCH_BUMP = 1   /* along the hand-set bump of cs_deploy_def.perturbation */
} cs_deploy_branching;

/* How the continuation chooses its steps (header note "Stepping"). */
typedef enum cs_deploy_stepping {
    CS_DEPLOY_STEP_ADAPTIVE = 0, /* solver steps grow and shrink, landing on each of the K output angles */
    CS_DEPLOY_STEP_FIXED = 1     /* one solver step per output angle (the K equal steps of earlier versions) */
} cs_deploy_stepping;

/* What the K output states of adaptive stepping are (header note "Outputs"). */
typedef enum cs_deploy_output_mode {
    CS_DEPLOY_OUTPUT_INTERPOLATED = 0, /* solver steps pass output angles; the states there interpolated */
    CS_DEPLOY_OUTPUT_EXACT = 1         /* solver steps land on every output angle (solved there) */
} cs_deploy_output_mode;

/* How to deploy. */
typedef struct cs_deploy_def {
    double target_angle;       /* target average opening angle ᾱ (rad), in (0, π); default NAN = use delta_angle */
    double delta_angle;        /* used when target_angle is NAN: target = current ᾱ + delta (rad); default 0 */
    int steps;                 /* output states K (>= 1): the equilibria at the K evenly spaced angles
                                  ᾱ0 + k (target − ᾱ0) / K, k = 1 .. K; with fixed stepping also the solver's
                                  steps; default 40 */
    cs_deploy_stepping stepping; /* header note "Stepping" (bump branching: always fixed); default
                                    CS_DEPLOY_STEP_FIXED */
    double limit_tol;          /* a solver step is a jump (limit point, snap-through) when the energy it
                                  released exceeds limit_tol times the actuation's work over it (header note
                                  "Limit points"); > 0; default 0.05 */
    bool predictor;            /* first-order predictor along ∂x* / ∂ᾱ; default true */
    double curvature_weight;   /* weight in [0, 1] of the path's second-order term in the prediction
                                  (header note); 0 = first order only; default 0.9 */
    cs_newton_def newton;      /* corrector options; default cs_newton_def_default() with gtol_rel 1e-7 (relative
                                  to Δ |∂²E/∂x_f∂ᾱ| where a prediction was made, header note), max_iter 1000 */
    double final_gtol_rel;     /* the last step is re-solved until |g_free| <= max(final_gtol_abs,
                                  final_gtol_rel s), s the step's scale Δ |∂²E/∂x_f∂ᾱ| where a prediction was
                                  made, else |g_free| at the start of that step's corrector; at most 50
                                  iterations; a stall or a spent budget of this tight solve (tolerance
                                  below round-off) is accepted; default 1e-12 */
    double final_gtol_abs;     /* absolute floor of the final tolerance; default 1e-13 */
    double perturbation;       /* the side to buckle to (signed): > 0 up (+z), < 0 down, 0 = none (default).
                                  Eigen branching: only its sign counts, 0 = the side of lower energy.
                                  Bump branching: the bump (m): before the first step's corrector every
                                  free out-of-plane coordinate (z of joint positions and of free rod vertices)
                                  gets z += perturbation · sin(π ξ) sin(π η), (ξ, η) ∈ [0, 1]² the position in
                                  the xy bounding box of the joints (zero on its border); also used once per
                                  step to escape a saddle (header note). */
    cs_deploy_branching branching; /* how critical points are passed (header note); default CS_DEPLOY_BRANCH_EIGEN */
    int branch_steps;          /* eigen branching: steps after a critical point corrected without stops and,
                                  without a forced side, each side followed before their energies are
                                  compared (>= 1); default 3 */
    double branch_tie;         /* ... relative energy difference below which the sides tie and up is kept;
                                  default 1e-8 */
    cs_eigen_def eigen;        /* the eigen-solver at critical points; default cs_eigen_def_default() */
    bool perturbation_relative; /* bump branching: when true, perturbation is in units of the diagonal of the
                                   joints' xy bounding box instead of metres (the same relative bump for a
                                   10 cm model and a 30 m pavilion); default false */
    const cs_stress_material *materials; /* optional nsegments entries: record the max von Mises per step;
                                            default NULL (max_von_mises = NAN) */
    cs_deploy_progress progress; /* optional per-step callback; default NULL */
    void *progress_ctx;          /* passed to progress */
    cs_deploy_output_mode outputs;  /* adaptive stepping's output states (header note "Outputs"; fixed stepping,
                                    bump branching and cable actuation: always exact); default
                                    CS_DEPLOY_OUTPUT_INTERPOLATED */
    cs_newton_report *start_report; /* optional (borrowed): receives the report of the equilibrium solve at the
                                       start (with the predictor, before the first step: its work is in no
                                       step's record), also when it fails; default NULL */
} cs_deploy_def;

/* Defaults (documented per field above). */
cs_deploy_def cs_deploy_def_default(void);

/* What one step did (at its converged, accepted state). */
typedef struct cs_deploy_step {
    double alpha_bar;            /* ᾱ of the step (rad) */
    double energy;               /* total elastic energy (J) */
    cs_rod_energy_terms terms;   /* stretch, bend, twist (J) */
    double torque;               /* τ = ∂E/∂ᾱ (N m) */
    double max_von_mises;        /* max over all rod vertices (Pa); NAN without materials */
    double max_abs_z;            /* max |z| of the joint positions minus that of the first joint (m) */
    int iterations;              /* Newton iterations of the step (corrector, escape and final solve) */
    int substeps;                /* solver steps accepted on the way to this output angle (fixed stepping: 1,
                                    or more where a critical point was located by halving) */
    int retries;                 /* adaptive stepping: solver steps rejected and halved (corrector failure
                                    within its budget, a critical point or a jump to locate) */
    bool limit_point;            /* the path jumped in this step: its branch folded in ᾱ and the state snapped
                                    through to another stable branch (header note "Limit points") */
    double energy_released;      /* ... the elastic energy released by the jump (J, > 0); 0 without one */
    int64_t factorizations;      /* numeric factorizations of the step (including the predictor's solve) */
    bool stable;                 /* unshifted reduced Hessian positive definite at the end of the step */
    bool escaped;                /* the step ended on a saddle and was re-corrected from the bump */
    int branch;                  /* eigen branching: +1 / −1 the step switched branches at a critical point,
                                    up / down along the critical mode; 0 none */
    double critical_eigenvalue;  /* ... the lowest eigenvalue there (unit-mass metric, 1/s²); NAN when none */
    double other_energy;         /* eigen branching, on the step where the two sides of a branch switch were
                                    compared: the energy of the side not kept (J); NAN otherwise */
    double lowest_eigenvalue;    /* estimate of the lowest eigenvalue of H_ff v = λ M v at the step's state
                                    (unit-mass metric, 1/s²; header note "Fold test"); NAN where the state
                                    is not stable */
    double fold_angle;           /* ᾱ (rad) of the fold that the estimates of this and the last step
                                    predict ahead, within three output steps; NAN when none */
    cs_status status;            /* corrector status (CS_OK when converged) */
    double seconds;              /* wall time of the step (s) */
    double seconds_factor;       /* of which numeric factorizations (s) */
    double seconds_assembly;     /* of which gradient and Hessian assembly (s) */
    bool interpolated;           /* the state is interpolated between two solver steps (header note "Outputs"),
                                    not solved: its work is that of the solver steps since the previous
                                    output (0 for a later output within the same step), lowest_eigenvalue
                                    NAN, stable that of the step's end */
} cs_deploy_step;

/* A record before any work: zeros, status CS_NOT_CONVERGED, NAN in every field where NAN means "none". */
cs_deploy_step cs_deploy_step_none(void);

/* Deploy lk from its current ᾱ (in q) to the target through def->steps output angles (header note).
 * q (in/out, nvars): start state (it is accepted first); on return the last accepted state.
 * steps: optional def->steps records (those not reached are zeroed, status CS_NOT_CONVERGED). The
 * progress callback sees each step once it is kept: after a branch switch, every step of the kept
 * side in turn (a stop leaves q at the step it stopped after, the later records not reached).
 * Returns CS_OK; CS_NOT_POSDEF when the final state is unstable; the corrector's status
 * (CS_NOT_CONVERGED, CS_STALLED, ...) when a step fails (q = last converged state, the
 * failed step recorded); CS_ERR_INVALID for a plain-mode linkage, a target outside (0, π),
 * a bad def or NaN input. */
cs_status cs_linkage_deploy(cs_linkage *lk, double *q, const cs_deploy_def *def, cs_deploy_step *steps,
                            cs_error *err);
/* Deploy lk by its cables (header note "Cable actuation"): from its current shortening to
 * target_shortening in [0, 1), ᾱ free, otherwise as cs_linkage_deploy (def's target_angle and
 * delta_angle unused). CS_ERR_INVALID also without cables, for a target outside [0, 1) or with ᾱ
 * fixed in the mask. */
cs_status cs_linkage_deploy_cables(cs_linkage *lk, double *q, double target_shortening, const cs_deploy_def *def,
                                   cs_deploy_step *steps, cs_error *err);


#ifdef __cplusplus
}
#endif
#endif
