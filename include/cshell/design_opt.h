/* cshell — the design optimization problem of a C-shell (thesis §3.5, Appendix A.6): the objective
 * and its adjoint gradient with respect to the design variables and the deployed opening angle.
 *
 * Design note. The design variables are q (cshell/design.h: node positions, control-point offsets)
 * and the deployed average opening angle ᾱ. For given (q, ᾱ) the deployed state x*(q, ᾱ) is the
 * stable equilibrium of the design's linkage with rest quantities p(q) (cs_design_rest_params), ᾱ
 * held, and a weak attraction A(x) of the joints to the target that removes the rigid motion
 * (thesis eq. 3.1: E/(Y V0) + 1e-5 T):
 *   x* = argmin_x E(x, p) + A(x),   A = a · Y V0 / l0² · F(x),
 * F the target's fitting function (½ Σ_j W_j ‖x_j − P(x_j)‖² + ½ Σ_j W'_j ‖x_j − x̂_j‖², the target
 * callback), Y V0 = Σ EA l̄ over the rod edges, l0 the deployed joints' bounding-box diagonal at the
 * start. The objective is (eq. 3.2)
 *   J(q, ᾱ) = E(x*, p)/E0 + w_T F(x*)/l0² + R(q, p)
 * with E0 the elastic energy of the start equilibrium and R the regularization terms (optional
 * callbacks of q and p). Its gradient (Appendix A.6) costs one back-solve with the factorization of
 * the equilibrium's reduced Hessian H (free variables f):
 *   H_ff λ = ∂J/∂x_f,   dJ/dp = ∂J/∂p − λᵀ ∂²E/∂x_f∂p,   dJ/dᾱ = ∂J/∂ᾱ − λᵀ H_fᾱ,
 *   dJ/dq = (dJ/dp) ∂p/∂q + ∂R/∂q   (cs_design_rest_vjp),
 * where ∂J/∂ᾱ = τ/E0 (τ the torque ∂E/∂ᾱ at fixed free variables).
 *
 * Warm starts: every evaluation starts from the last successful equilibrium, moved by its first-
 * order sensitivity δx_f = −H⁻¹ (∂²E/∂x_f∂p δp + H_fᾱ δᾱ) (the deployment's tangent trick). A
 * trial whose equilibrium solve fails or ends on an unstable state is reported (CS_NOT_CONVERGED,
 * the linkage restored to the last good state): the optimizer must shorten or reject the step,
 * never use a value. */
#ifndef CSHELL_DESIGN_OPT_H
#define CSHELL_DESIGN_OPT_H

#include "cshell/base.h"
#include "cshell/deploy.h"
#include "cshell/design.h"
#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "cshell/stress.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A term of the objective that depends on the design only: value, and when gq / gp are not NULL
 * its gradients added into gq (with respect to q, cs_design_nvars entries) and gp (with respect to
 * the linkage's rest parameters p, cs_linkage_nparams entries). */
typedef struct cs_design_term {
    void *ctx;
    cs_status (*eval)(void *ctx, const double *q, const double *p, double *value, double *gq, double *gp,
                      cs_error *err);
    double weight; /* the term enters J as weight · value */
    /* Optional: hq += ∂²/∂q² · dq and hp += ∂²/∂p² · dp (the term's own curvature; mixed q–p terms
     * are not supported); NULL = none (the Hessian-vector product then leaves the term out). */
    cs_status (*hvp)(void *ctx, const double *q, const double *p, const double *dq, const double *dp, double *hq,
                     double *hp, cs_error *err);
} cs_design_term;

/* Options of the problem. */
typedef struct cs_design_opt_def {
    double w_target;       /* w_T: weight of the fitting term F/l0² in J; default 1e3 */
    double attraction;     /* a: weight of the equilibrium's attraction to the target (relative to Y V0 / l0²);
                              default 1e-5 (thesis §3.4) */
    cs_deploy_def deploy;  /* the start deployment from the linkage's state to alpha (steps, perturbation);
                              default cs_deploy_def_default() with 20 steps and bump branching (the
                              perturbation's bump pushes the interior to the target's side) */
    cs_newton_def newton;  /* the equilibrium solves; default cs_newton_def_default() with 200 iterations */
    int nterms;            /* design terms of R (default 0) */
    const cs_design_term *terms;
} cs_design_opt_def;

/* Defaults (documented per field). */
cs_design_opt_def cs_design_opt_def_default(void);

/* What one evaluation computed. */
typedef struct cs_design_opt_eval {
    double objective;      /* J */
    double energy;         /* E(x*) (J) */
    double energy_term;    /* E/E0 */
    double target_term;    /* w_T F/l0² */
    double regularization; /* Σ weight · value of the design terms */
    int newton_iterations; /* of this evaluation's equilibrium solve */
    bool predicted;        /* the solve started from the first-order prediction */
} cs_design_opt_eval;

typedef struct cs_design_opt cs_design_opt;

/* The problem for design d at q0 (copied) with the design's flat linkage lk (borrowed; made from
 * cs_design_to_linkage_def at q0 or its file equivalent, average-angle mode; a pinned joint holds
 * the rigid motion during the start deployment, then is released and the attraction replaces it;
 * without one the attraction holds it throughout) deployed here to the average angle alpha (rad); target: the
 * fitting function F of the joint positions (cshell/linkage.h's joint potential, value, gradient
 * and Hessian blocks; borrowed). The start equilibrium sets E0 and l0. */
cs_design_opt *cs_design_opt_create(cs_design *d, const double *q0, cs_linkage *lk, double alpha,
                                    const cs_joint_potential *target, const cs_design_opt_def *def, cs_error *err);
/* Free and null (the linkage is left at the last good equilibrium, without the attraction). */
void cs_design_opt_destroy(cs_design_opt **o);

/* Number of design variables (cs_design_nvars) and E0, l0 of the start. */
int64_t cs_design_opt_nvars(const cs_design_opt *o);
double cs_design_opt_energy0(const cs_design_opt *o);
double cs_design_opt_length(const cs_design_opt *o);

/* Evaluate J at (q, alpha), and when gq is not NULL its gradient (gq: nvars entries, g_alpha: one).
 * CS_OK; CS_NOT_CONVERGED when the equilibrium solve fails or is unstable, or a segment's chord is
 * shorter than twice a stacking offset at its joints (no linkage has it; nothing else changed);
 * an error status for invalid input (e.g. a degenerate design). */
cs_status cs_design_opt_evaluate(cs_design_opt *o, const double *q, double alpha, cs_design_opt_eval *ev,
                                 double *gq, double *g_alpha, cs_error *err);

/* A smoothed maximum of the stress at the last successful evaluation (else the start equilibrium):
 * S = the von Mises p-norm of its equilibrium x* (cs_linkage_von_mises_pnorm of cshell/design_terms.h:
 * materials one per segment, exponent p >= 1), max (may be NULL) the largest vertex stress (Pa), and
 * when gq is not NULL (then g_alpha too) the total derivatives of S(x*(q, ᾱ), p(q)) through the
 * equilibrium, by one back-solve with its factorization (the objective's adjoint, design note):
 *   H_ff λ = ∂S/∂x_f,  dS/dp = ∂S/∂p − λᵀ ∂²E/∂x_f∂p,  dS/dᾱ = ∂S/∂ᾱ − λᵀ H_fᾱ,  dS/dq = (dS/dp) ∂p/∂q
 * (gq: nvars entries, Pa per unit of q; g_alpha: Pa/rad). Changes no state: the objective's gradient
 * and Hessian-vector product stay valid. */
cs_status cs_design_opt_stress(cs_design_opt *o, const cs_stress_material *materials, double exponent, double *value,
                               double *max, double *gq, double *g_alpha, cs_error *err);

/* Hessian-vector product of J at the last evaluation, which must have computed the gradient:
 * (hq, h_alpha) = ∇²J (vq, v_alpha). Exact for the elastic energy term (the reduced Hessian
 * ∂²E/∂u² − ∂²E/∂u∂x H⁻¹ ∂²E/∂x∂u over u = (p, ᾱ), with the attraction's share) and for the rest
 * map's own curvature (by central differences of its VJP with the adjoint's dJ/dp), Gauss–Newton for
 * the fitting term (the residual's second-order sensitivity left out: exact where the deployed
 * joints lie on the target), and the design terms' own hvp. Costs two back-solves and no
 * equilibrium solve. */
cs_status cs_design_opt_hvp(cs_design_opt *o, const double *vq, double v_alpha, double *hq, double *h_alpha,
                            cs_error *err);

/* Continue from a saved equilibrium (a checkpoint): the linkage state state (size numbers of
 * cs_linkage_snapshot_data, saved after the successful evaluation at q, alpha of a problem built the
 * same way) is restored and (q, alpha) evaluated there as cs_design_opt_evaluate does, but without
 * solving: the state is that evaluation's equilibrium, so the values and derivatives are bitwise
 * those of the saved run (CS_NOT_CONVERGED when it is not stable). */
cs_status cs_design_opt_restart(cs_design_opt *o, const double *state, int64_t size, const double *q, double alpha,
                                cs_design_opt_eval *ev, double *gq, double *g_alpha, cs_error *err);
/* The saved state of the last successful evaluation (size numbers, owned by o): for checkpoints. */
const double *cs_design_opt_state(const cs_design_opt *o, int64_t *size);

/* The linkage at the last successful evaluation (its equilibrium), and that evaluation's design. */
cs_linkage *cs_design_opt_linkage(const cs_design_opt *o);
const double *cs_design_opt_last_q(const cs_design_opt *o);
double cs_design_opt_last_alpha(const cs_design_opt *o);

#ifdef __cplusplus
}
#endif
#endif
