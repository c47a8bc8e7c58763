/* cshell — a whole design optimization run (thesis §3.5, §3.7): the problem of cshell/design_opt.h
 * with its regularizers and the minimum-angle constraint, scaled and handed to an optimizer of
 * cshell/optimizer.h, with a history, the best design and checkpoints that resume a run.
 *
 * Design note. The optimizer sees the scaled variables z (docs/optimize.md "Variables"):
 *   z = (x_i / L, y_i / L for every node,  o_s,k / ℓ_s for every control-point offset,  ᾱ),
 * L the bounding-box diagonal of the initial nodes, ℓ_s the chord of segment s in the initial design,
 * ᾱ in radians (left out when the angle is held). A symmetric design (cs_design_symmetry) is
 * optimized through its reduced variables: the same scaling of its base nodes and offsets, q = Q(z),
 * gradients and products pulled back by (∂Q/∂z)ᵀ. The objective is J of cs_design_opt plus
 * w_ip R_ip + w_κ R_κ (cshell/design_terms.h); the constraints are the smooth minimum flat opening
 * angle c(q) = −LSE(α(q), s) − ε ≥ 0 (§3.5) and, optionally, the stress limit
 * c_σ(q, ᾱ) = 1 − S(x*, p(q)) / (f σ_yield) ≥ 0, S the von Mises p-norm of the deployed equilibrium
 * (cs_design_opt_stress; the thesis crops its stress plots at the yield stress, Fig. 3.15, and names
 * the maximum stress as an objective for future work, §5.9), in this order (m = 0, 1 or 2 rows). Gradients are the adjoint ones (Appendix A.6); Newton–CG
 * also gets exact Hessian-vector products of J (cs_design_opt_hvp), re-evaluating the equilibrium
 * when the product is asked at a point other than the last one evaluated.
 *
 * A run advances one optimizer iteration at a time, so that between iterations the whole run can be
 * saved (cs_design_optimizer_save: the Newton–CG state, the linkage's equilibrium of the last
 * evaluation with its design, the history) and a later process can continue it
 * (cs_design_optimizer_load on an optimizer created the same way): the same iterates as an
 * uninterrupted run, up to the equilibrium's Newton tolerance. Ipopt and SLSQP run in one go and
 * cannot be resumed. */
#ifndef CSHELL_DESIGN_OPTIMIZE_H
#define CSHELL_DESIGN_OPTIMIZE_H

#include "cshell/base.h"
#include "cshell/design.h"
#include "cshell/design_opt.h"
#include "cshell/design_terms.h"
#include "cshell/linkage.h"
#include "cshell/optimizer.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One row of the history: an accepted iterate (iteration 0: the start). */
typedef struct cs_design_optimize_row {
    int64_t iteration;
    double objective;      /* J */
    double energy_term;    /* E/E0 */
    double target_term;    /* w_T F/l0² */
    double regularization; /* w_ip R_ip + w_κ R_κ */
    double energy;         /* E (J) */
    double constraint;     /* c(q) (rad; ≥ 0 feasible); NAN without the constraint */
    double min_angle;      /* smallest flat opening angle (rad) */
    double alpha;          /* deployed average opening angle (rad) */
    double step;           /* norm of the step in z (0: rejected) */
    int64_t evaluations;   /* equilibrium solves so far */
    int64_t newton_iterations; /* Newton iterations of those solves so far */
    double seconds;        /* wall time so far (all runs) */
} cs_design_optimize_row;

/* Options of a run. */
typedef struct cs_design_optimize_def {
    cs_design_opt_def problem; /* the equilibrium and objective (w_target, attraction, deployment, Newton);
                                  default cs_design_opt_def_default(); its terms are set here */
    cs_opt_def optimizer;      /* method and stop rules; default cs_opt_def_default() with 100 iterations,
                                  ftol_rel 1e-5 over 5 iterations, gtol 1e-6 and xtol 1e-6 */
    double w_fairness;         /* w_ip of R_ip (l0 = the layout's size L); default 1 */
    double w_curvature;        /* w_κ of R_κ; default 0 */
    bool min_angle;            /* the minimum-angle constraint; default true */
    cs_min_angle_def angle;    /* its s and ε; default cs_min_angle_def_default() (0.01, π/128) */
    bool fix_alpha;            /* hold the deployed angle (not a variable); default false */
    bool hessian_products;     /* give Newton–CG the Hessian-vector products of J (else it builds an L-BFGS
                                  model from gradients); default true */
    double alpha_lower, alpha_upper; /* bounds of ᾱ (rad); default 1° and 179° */
    double max_stress_fraction; /* f of the stress constraint c_σ = 1 − S/(f σ_yield) ≥ 0 (design note); 0 = off
                                  (default) */
    double stress_exponent;    /* p of the p-norm S, >= 1; default 8 (S lies in [σ_max, n^(1/p) σ_max] over the n
                                  stress vertices: larger p is closer to σ_max and less smooth) */
    double yield_stress;       /* σ_yield (Pa), > 0 when the stress constraint is on */
    const cs_stress_material *stress_materials; /* one per segment of the linkage (borrowed), when it is on */
    const cs_design_symmetry *symmetry; /* optional (borrowed, of the design): vary the base nodes and offsets
                                  only (z from its reduced variables, q = Q(z)); default NULL (all of q) */
    /* Called after every iteration (row: the new iterate); returning false stops the run cleanly. */
    bool (*on_iteration)(void *ctx, const cs_design_optimize_row *row);
    void *ctx;
} cs_design_optimize_def;

/* Defaults (documented per field). */
cs_design_optimize_def cs_design_optimize_def_default(void);

typedef struct cs_design_optimizer cs_design_optimizer;

/* A run for design d at q0 (copied), its flat linkage lk (borrowed, as cs_design_opt_create takes it),
 * deployed angle alpha (rad) and fitting function target (borrowed): builds the problem, deploys and
 * evaluates the start (history row 0). */
cs_design_optimizer *cs_design_optimizer_create(cs_design *d, const double *q0, cs_linkage *lk, double alpha,
                                                const cs_joint_potential *target, const cs_design_optimize_def *def,
                                                cs_error *err);
/* Free and null. */
void cs_design_optimizer_destroy(cs_design_optimizer **o);

/* Run until a stop rule of def.optimizer fires (iterations counted over all runs of a resumed one;
 * time_limit for this call) or on_iteration says stop. report: how it ended. Returns CS_OK when
 * converged, CS_NOT_CONVERGED for the other endings, an error status otherwise. */
cs_status cs_design_optimizer_run(cs_design_optimizer *o, cs_opt_report *report, cs_error *err);

/* The best feasible design so far (nvars entries) and its deployed angle. */
const double *cs_design_optimizer_best_q(const cs_design_optimizer *o);
double cs_design_optimizer_best_alpha(const cs_design_optimizer *o);
/* Evaluate the best design, leaving its equilibrium in the linkage (for outputs); ev may be NULL. */
cs_status cs_design_optimizer_settle(cs_design_optimizer *o, cs_design_opt_eval *ev, cs_error *err);
/* The history (rows 0 .. count−1), owned by o. */
const cs_design_optimize_row *cs_design_optimizer_history(const cs_design_optimizer *o, int64_t *count);
/* Where the time of a run went (all runs of a resumed one count from its load). */
typedef struct cs_design_optimize_stats {
    int64_t evaluations, gradients, hvps; /* equilibrium solves (successful), adjoint gradients, products */
    int64_t failed;                       /* trial points that could not be evaluated */
    double seconds_eval;                  /* in evaluations: equilibrium solves, adjoint, constraint */
    double seconds_hvp;                   /* in Hessian-vector products */
    double seconds_restore;               /* restoring the accepted iterate's equilibrium */
    double seconds_failed;                /* in evaluations of trial points that could not be evaluated */
} cs_design_optimize_stats;
cs_design_optimize_stats cs_design_optimizer_stats(const cs_design_optimizer *o);

/* The underlying problem (E0, l0, the linkage). */
cs_design_opt *cs_design_optimizer_problem(const cs_design_optimizer *o);

/* Serialize the run between iterations (Newton–CG only) into a new buffer (*buf, cs_free it; "CSDOPT01",
 * exact doubles). */
cs_status cs_design_optimizer_save(const cs_design_optimizer *o, unsigned char **buf, size_t *size, cs_error *err);
/* Continue a saved run on an optimizer created with the same design, q0, alpha, target and options:
 * CS_ERR_PARSE for a damaged buffer, CS_ERR_INVALID when it belongs to another problem. */
cs_status cs_design_optimizer_load(cs_design_optimizer *o, const unsigned char *buf, size_t size, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
