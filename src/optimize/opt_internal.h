/* Shared by the optimizer backends (cshell/optimizer.h): counted evaluations, the best point, the
 * stop rules after each iteration, the KKT measure and the report. */
#ifndef CS_OPT_INTERNAL_H
#define CS_OPT_INTERNAL_H

#include "cshell/optimizer.h"

/* What persists across runs (Newton–CG serializes it with its state): counters, the objective
 * history of the relative-decrease rule, and the best point with its derivatives. */
typedef struct csi_opt_track {
    int64_t n;
    int m;
    int64_t evals, failed;   /* evaluations, of which failed */
    int64_t consecutive;     /* failed evaluations since the last good one */
    bool have_best;
    double best_f, best_viol;
    double *best_z, *best_g, *best_c, *best_jac; /* n, n, m, m × n */
    int fwin;                /* ftol window K: fhist holds the last K + 1 accepted iterates' f */
    int64_t nhist;           /* accepted iterates recorded so far */
    double *fhist;           /* ring of K + 1 entries; NaN for an infeasible iterate */
    double *work;            /* scratch of csi_opt_kkt_estimate (allocated here: nothing allocates late) */
} csi_opt_track;

/* One run of a backend: the problem, options, clock and how it ended. */
typedef struct csi_opt_run {
    const cs_opt_problem *p;
    const cs_opt_def *def;
    csi_opt_track *t;
    double t0;
    bool done;                       /* a stop rule fired (status, message set) */
    cs_opt_status status;
    char message[CS_ERROR_MSG_LEN];
    cs_status error;                 /* for CS_OPT_ERROR: the status of the failure */
} csi_opt_run;

/* One evaluation kept on its point, for backends that ask for f, ∇f, c and the Jacobian in separate
 * calls at the same point (Ipopt, NLopt). */
typedef struct csi_opt_cache {
    bool cached, ok;
    double *x, f, *g, *c, *jac; /* n, n, m, m × n */
} csi_opt_cache;

/* Allocate the cache's arrays (empty). */
cs_status csi_opt_cache_init(csi_opt_cache *q, int64_t n, int m, cs_error *err);
/* Free the cache's arrays and zero it. */
void csi_opt_cache_free(csi_opt_cache *q);
/* Make the cache hold x (evaluating unless x has the cached point's bits); true when it could be
 * evaluated and the run goes on. */
bool csi_opt_cache_eval(csi_opt_run *r, csi_opt_cache *q, const double *x);

/* Allocate the arrays of t (zeroed counters, no best point). */
cs_status csi_opt_track_init(csi_opt_track *t, int64_t n, int m, int fwin, cs_error *err);
/* Free the arrays of t and zero it. */
void csi_opt_track_free(csi_opt_track *t);
/* Check the problem and options (every public entry). */
cs_status csi_opt_check(const cs_opt_problem *p, const cs_opt_def *def, cs_error *err);
/* Start a run: clock, nothing stopped. */
void csi_opt_run_begin(csi_opt_run *r, const cs_opt_problem *p, const cs_opt_def *def, csi_opt_track *t);
/* Record that a stop rule fired (the first one wins); returns false. */
bool csi_opt_stop(csi_opt_run *r, cs_opt_status status, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* Evaluate everything at z (g: n, c: m, jac: m × n; c and jac may be NULL when m = 0), count it and
 * keep the best point. Returns CS_OK, CS_NOT_CONVERGED (z cannot be evaluated, outputs undefined), or
 * an error (the run is stopped with CS_OPT_ERROR and the problem's message). Past time_limit the run
 * is stopped (CS_OPT_TIME_LIMIT) after a good evaluation, whose values the backend may still use. */
cs_status csi_opt_eval(csi_opt_run *r, const double *z, double *f, double *g, double *c, double *jac);
/* After iteration iter at z: record f when the step was accepted, print the iteration line, call the
 * iteration callback and check max_iterations, time_limit and ftol_rel. False when the run must stop. */
bool csi_opt_iteration_end(csi_opt_run *r, int64_t iter, const double *z, double f, const double *c,
                           double step_norm, bool accepted);
/* max_i max(0, −c_i). */
double csi_opt_max_violation(int m, const double *c);
/* ∞-norm of P(z − G) − z, P the projection onto the bounds (NULL: none). */
double csi_opt_projected_norm(int64_t n, const double *z, const double *lower, const double *upper,
                              const double *G);
/* KKT residual at z from g, c, jac with least-squares multipliers λ ≥ 0 of the constraints with
 * c_i ≤ √ctol: max(projected norm of g − Jᵀλ, max_i |min(c_i, λ_i)|). work: n + m(m + 3) doubles. */
double csi_opt_kkt_estimate(const cs_opt_problem *p, const double *z, const double *g, const double *c,
                            const double *jac, double ctol, double *work);
/* Fill the report (best point into z; kkt: NaN = estimate it at the best point) and return CS_OK,
 * CS_NOT_CONVERGED or the run's error, with err set for the latter two. */
cs_status csi_opt_finish(csi_opt_run *r, int64_t iterations, double kkt, double *z, cs_opt_report *rep,
                         cs_error *err);

/* The library backends (z: start in, best out). */
cs_status csi_opt_ipopt(const cs_opt_problem *p, const cs_opt_def *def, double *z, cs_opt_report *rep,
                        cs_error *err);
cs_status csi_opt_slsqp(const cs_opt_problem *p, const cs_opt_def *def, double *z, cs_opt_report *rep,
                        cs_error *err);

#endif
