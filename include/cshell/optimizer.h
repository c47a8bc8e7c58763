/* cshell — a smooth optimizer for design problems (thesis §3.5, §3.7): minimize f(z) over n scaled
 * variables subject to m inequality constraints c_i(z) ≥ 0 and optional simple bounds, with three
 * interchangeable backends behind cs_opt_minimize.
 *
 * Design note. The objective of a C-shell design is expensive (an equilibrium solve per evaluation)
 * and comes with an exact adjoint gradient; some trial points cannot be evaluated at all (the
 * equilibrium solve fails). The problem therefore evaluates everything at a point in one call (value,
 * gradient, constraints, their Jacobian), may answer CS_NOT_CONVERGED ("this point cannot be
 * evaluated": the backend shortens or rejects the step and never uses a value there), and may offer
 * Hessian-vector products of the objective. Every backend returns the best feasible point it
 * evaluated, not the last one.
 *
 *   CS_OPT_NEWTON_CG  trust-region Newton–CG (Steihaug–Toint truncated CG; Nocedal & Wright 2006,
 *                     Alg. 4.1 and 7.2) on the problem's HVP, or on an L-BFGS model (unrolled BFGS
 *                     products, N&W §7.2) without one; constraints by an augmented Lagrangian outer
 *                     loop (Powell–Hestenes–Rockafellar, as in ALGENCAN: Birgin & Martínez 2014),
 *                     bounds by projection. Deterministic; its whole state can be saved and resumed
 *                     bitwise (cs_opt_state).
 *   CS_OPT_IPOPT      Ipopt 3.11 (interior point filter line search, limited-memory Hessian).
 *   CS_OPT_SLSQP      NLopt's SLSQP (dense SQP, O(n³) per iteration: a few hundred variables). */
#ifndef CSHELL_OPTIMIZER_H
#define CSHELL_OPTIMIZER_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cs_opt_method {
    CS_OPT_NEWTON_CG = 0, /* trust-region Newton–CG with an augmented Lagrangian (this library) */
    CS_OPT_IPOPT = 1,     /* Ipopt, limited-memory quasi-Newton Hessian */
    CS_OPT_SLSQP = 2      /* NLopt SLSQP */
} cs_opt_method;

/* How a run ended. */
typedef enum cs_opt_status {
    CS_OPT_CONVERGED = 0,         /* a convergence rule fired (KKT tolerance, or relative decrease) */
    CS_OPT_MAX_ITERATIONS = 1,    /* max_iterations reached */
    CS_OPT_TIME_LIMIT = 2,        /* time_limit reached */
    CS_OPT_STOPPED = 3,           /* the iteration callback returned false */
    CS_OPT_FAILED_EVALUATIONS = 4,/* trial points could not be evaluated and no shorter step helped
                                     (or the start point itself could not be evaluated) */
    CS_OPT_STALLED = 5,           /* no further progress possible (trust region or line search collapsed,
                                     constraints not satisfiable, backend gave up) */
    CS_OPT_ERROR = 6              /* an evaluation or the backend returned an error */
} cs_opt_status;

/* What the iteration callback sees after each iteration. */
typedef struct cs_opt_iteration {
    int64_t iteration;     /* 1, 2, ...: iterations done so far */
    const double *z;       /* the current iterate (n entries; valid during the call only) */
    double f;              /* objective at z */
    const double *c;       /* constraints at z (m entries; NULL when m = 0) */
    double max_violation;  /* max_i max(0, −c_i(z)) */
    double step_norm;      /* Euclidean norm of the step taken in this iteration (0: step rejected) */
    int64_t evaluations;   /* evaluations of the problem so far */
} cs_opt_iteration;

/* The problem. z has n entries; arrays are dense, jac is m × n row-major (jac[i*n + j] = ∂c_i/∂z_j). */
typedef struct cs_opt_problem {
    int64_t n;             /* variables, ≥ 1 */
    int m;                 /* inequality constraints c_i(z) ≥ 0, ≥ 0 */
    const double *lower;   /* n lower bounds (borrowed), or NULL for none; −INFINITY entries are free */
    const double *upper;   /* n upper bounds (borrowed), or NULL for none; +INFINITY entries are free */
    void *ctx;             /* passed to every callback */
    /* Evaluate at z: *f, and when not NULL grad (n), c (m), jac (m × n). Returns CS_OK,
       CS_NOT_CONVERGED when z cannot be evaluated (the backend shortens or rejects the step; outputs
       are ignored), or an error status with err filled (the run stops with CS_OPT_ERROR). A
       non-finite output counts as a point that cannot be evaluated. Required. */
    cs_status (*eval)(void *ctx, const double *z, double *f, double *grad, double *c, double *jac,
                      cs_error *err);
    /* out = ∇²f(z) v, at an iterate z where eval succeeded (not necessarily the last point evaluated:
       a problem that can only differentiate at its last evaluation must re-evaluate when z differs).
       Optional (NULL): Newton–CG then uses its L-BFGS model; the other backends never call it. */
    cs_status (*hvp)(void *ctx, const double *z, const double *v, double *out, cs_error *err);
    /* Called after each iteration; returning false stops the run cleanly (CS_OPT_STOPPED). Optional. */
    bool (*on_iteration)(void *ctx, const cs_opt_iteration *it);
} cs_opt_problem;

/* Options: the method, the stop rules, and the Newton–CG parameters. */
typedef struct cs_opt_def {
    cs_opt_method method;   /* default CS_OPT_NEWTON_CG */
    int64_t max_iterations; /* stop after this many iterations (Newton–CG: trust-region iterations, a
                               rejected step included; Ipopt: its iterations; SLSQP: accepted line
                               searches); default 1000 */
    double time_limit;      /* stop after this many seconds of wall clock (checked after each evaluation
                               and iteration; the run ends at the end of that iteration); 0 = none
                               (default) */
    double ftol_rel;        /* stop (converged) when the objective of feasible iterates changed by at
                               most ftol_rel · max(|f|, 1e-300) over the last ftol_window accepted
                               iterations (|f_{k−K} − f_k|: an interior-point or SQP iterate may raise
                               f); 0 = off (default) */
    int ftol_window;        /* K of ftol_rel, ≥ 1; default 10 */
    double xtol;            /* Newton–CG: stop (converged) when a step is rejected at a feasible iterate and
                               the trust radius falls below xtol · max(1, ‖z‖∞): steps that small no longer
                               change the design, and the objective's own noise (an equilibrium solved to a
                               tolerance) decides their ratio; 0 = off (default) */
    double gtol;            /* KKT tolerance: ∞-norm of the projected gradient of the Lagrangian
                               (Ipopt: its tol and dual_inf_tol); default 1e-6 */
    double ctol;            /* constraint tolerance: a point is feasible when max_i max(0, −c_i) ≤ ctol,
                               and complementarity |min(c_i, λ_i)| ≤ ctol; default 1e-6 */
    int verbosity;          /* 0 silent (default); 1 one line per iteration on stderr; 2 also the
                               backend's own output (Ipopt print level 5) */
    /* Newton–CG (CS_OPT_NEWTON_CG); fixed when its state is created */
    double radius0;         /* initial trust-region radius in units of z; default 1 */
    double radius_max;      /* largest radius; default 1e4 */
    int lbfgs_memory;       /* L-BFGS pairs kept when the problem has no HVP, 1..100; default 10 */
    int cg_max_iterations;  /* CG iterations per step; 0 = min(n, 500) (default) */
    double penalty0;        /* initial augmented-Lagrangian penalty μ; default 10 */
    int max_failures;       /* consecutive trial points that cannot be evaluated before giving up
                               (CS_OPT_FAILED_EVALUATIONS); default 30 */
} cs_opt_def;

/* Defaults (documented per field). */
cs_opt_def cs_opt_def_default(void);

/* What a run did. */
typedef struct cs_opt_report {
    cs_opt_status status;
    char message[CS_ERROR_MSG_LEN]; /* one line naming the rule that stopped the run */
    int64_t iterations;         /* iterations done (Newton–CG: in all runs of its state) */
    int64_t evaluations;        /* calls of eval (Newton–CG: in all runs of its state) */
    int64_t failed_evaluations; /* of those, points that could not be evaluated */
    double f;                   /* objective at the returned z (+INFINITY when none was evaluated) */
    double max_violation;       /* max_i max(0, −c_i) at the returned z */
    double kkt;                 /* KKT residual: ∞-norm of the projected Lagrangian gradient at the returned
                                   z (multipliers: Newton–CG's; Ipopt and SLSQP: least-squares estimate
                                   on the nearly active constraints) */
    bool feasible;              /* max_violation ≤ ctol */
    double seconds;             /* wall time of this run */
} cs_opt_report;

/* Minimize from z (n entries, in: start, projected onto the bounds; out: the best feasible point
 * evaluated, else the least infeasible one; unchanged when none could be evaluated). Returns CS_OK
 * when converged, CS_NOT_CONVERGED for the other outcomes of report->status, or an error (invalid
 * problem or options, an evaluation error, a backend failure: report->status CS_OPT_ERROR). */
cs_status cs_opt_minimize(const cs_opt_problem *p, const cs_opt_def *def, double *z, cs_opt_report *report,
                          cs_error *err);

/* Name of a method ("newton-cg", "ipopt", "slsqp"). */
const char *cs_opt_method_name(cs_opt_method method);
/* Method by name; false when unknown. */
bool cs_opt_method_from_name(const char *name, cs_opt_method *out);
/* Name of a run outcome ("converged", "max_iterations", "time_limit", "stopped", "failed_evaluations",
 * "stalled", "error"). */
const char *cs_opt_status_name(cs_opt_status status);

/* ---- Resumable Newton–CG --------------------------------------------------------------------
 * The whole state of a Newton–CG run: iterate with its values and derivatives, trust radius,
 * multipliers, penalty, inner tolerance, L-BFGS pairs, counters, the objective history of the
 * relative-decrease rule, and the best point. A run stopped after iteration k (by any stop rule),
 * saved, loaded and run again with the same problem and options produces bitwise the same iterates
 * as an uninterrupted run: it resumes without re-evaluating its iterate. */
typedef struct cs_opt_state cs_opt_state;

/* A fresh state at z0 (n entries, copied) for problem p with the Newton–CG parameters of def
 * (radius0, radius_max, lbfgs_memory, cg_max_iterations, penalty0, max_failures, ftol_window);
 * nothing is evaluated yet. */
cs_status cs_opt_state_create(const cs_opt_problem *p, const cs_opt_def *def, const double *z0,
                              cs_opt_state **out, cs_error *err);
/* Free a state and NULL the pointer (accepts a pointer to NULL). */
void cs_opt_state_destroy(cs_opt_state **s);
/* Run Newton–CG from the state until a stop rule of def fires (max_iterations counts the state's
 * iterations in all runs; time_limit this run's); the state is updated in place and z (n entries)
 * receives the best point. def->method is ignored. Returns like cs_opt_minimize. */
cs_status cs_opt_state_run(cs_opt_state *s, const cs_opt_problem *p, const cs_opt_def *def, double *z,
                           cs_opt_report *report, cs_error *err);
/* The state's current iterate (n entries) and iteration count. */
const double *cs_opt_state_z(const cs_opt_state *s);
/* Iterations done in all runs of the state. */
int64_t cs_opt_state_iterations(const cs_opt_state *s);
/* Serialize the state into a new byte buffer (*buf, freed with cs_free; *size bytes): exact IEEE
 * doubles, little-endian, versioned ("CSOPTST1"). */
cs_status cs_opt_state_save(const cs_opt_state *s, unsigned char **buf, size_t *size, cs_error *err);
/* A state from a buffer of cs_opt_state_save; CS_ERR_PARSE when it is truncated, of another version
 * or inconsistent. */
cs_status cs_opt_state_load(const unsigned char *buf, size_t size, cs_opt_state **out, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
