/* The SLSQP backend (cshell/optimizer.h, CS_OPT_SLSQP): NLopt's SLSQP (Kraft 1988), dense SQP with a
 * BFGS Hessian and an L1 merit line search. NLopt wants constraints fc(z) ≤ 0: it gets −c(z) and −∇c.
 *
 * Evaluations are cached on the point: NLopt asks for f and then for the constraints at the same z,
 * and for a gradient only where a line search ended (a new iterate), which is where an iteration is
 * counted and the stop rules are checked (our KKT estimate against gtol, the iteration callback,
 * max_iterations, ftol_rel; time_limit after every evaluation, as for every backend).
 *
 * A point that cannot be evaluated, during a line search (no gradient asked), gets the iterate's
 * value plus a penalty 1e6 (1 + |f|) and the iterate's constraint values: its merit is far above the
 * iterate's, so SLSQP's line search shortens the step (by its factor ≥ 0.1), and the value never
 * enters the BFGS update, which only sees gradients at accepted iterates. Should SLSQP ever ask for a
 * gradient at such a point, the run is stopped and restarted from the last iterate (a fresh BFGS
 * matrix, so a short first step), at most max_failures times. */
#include <math.h>
#include <string.h>

#include <nlopt.h>

#include "optimize/opt_internal.h"

#define FAIL_PENALTY 1e6

typedef struct sqctx {
    csi_opt_run *run;
    const cs_opt_problem *p;
    nlopt_opt opt;
    int64_t n;
    int m;
    csi_opt_cache e;                         /* the cached evaluation */
    bool have_it;                            /* an iterate of this restart exists */
    double *zi, fi, *gi, *ci, *jaci;         /* the last iterate and its values */
    bool restart;
    int64_t iterations;
} sqctx;

static bool ensure(sqctx *q, const double *x)
{
    return csi_opt_cache_eval(q->run, &q->e, x) && !q->run->done;
}

/* x is a new iterate (its gradient was asked for): count the iteration and check the stop rules. */
static void at_iterate(sqctx *q, const double *x)
{
    size_t n = (size_t)q->n, m = (size_t)q->m;
    double step = 0;
    if (q->have_it)
        for (size_t j = 0; j < n; ++j) step += (x[j] - q->zi[j]) * (x[j] - q->zi[j]);
    bool counted = q->have_it;
    memcpy(q->zi, x, n * sizeof(double));
    memcpy(q->gi, q->e.g, n * sizeof(double));
    if (m) {
        memcpy(q->ci, q->e.c, m * sizeof(double));
        memcpy(q->jaci, q->e.jac, m * n * sizeof(double));
    }
    q->fi = q->e.f;
    q->have_it = true;
    if (counted) {
        ++q->iterations;
        if (!csi_opt_iteration_end(q->run, q->iterations, x, q->e.f, q->e.c, sqrt(step), true)) return;
    }
    const cs_opt_def *def = q->run->def;
    double kkt = csi_opt_kkt_estimate(q->p, x, q->e.g, q->e.c, q->e.jac, def->ctol, q->run->t->work);
    if (kkt <= def->gtol && csi_opt_max_violation(q->m, q->e.c) <= def->ctol)
        csi_opt_stop(q->run, CS_OPT_CONVERGED, "KKT residual %.3g <= gtol %g (least-squares multipliers)", kkt, def->gtol);
}

static double objective(unsigned n, const double *x, double *grad, void *data)
{
    sqctx *q = data;
    if (!ensure(q, x)) {
        if (q->run->done) {
            nlopt_force_stop(q->opt);
            return HUGE_VAL;
        }
        if (grad || !q->have_it) { /* a gradient (or the start) where the point cannot be evaluated */
            if (!q->have_it) csi_opt_stop(q->run, CS_OPT_FAILED_EVALUATIONS, "the start point cannot be evaluated");
            q->restart = true;
            nlopt_force_stop(q->opt);
            return HUGE_VAL;
        }
        return q->fi + FAIL_PENALTY * (1 + fabs(q->fi));
    }
    if (grad) {
        memcpy(grad, q->e.g, n * sizeof(double));
        at_iterate(q, x);
        if (q->run->done) nlopt_force_stop(q->opt);
    }
    return q->e.f;
}

static void constraints(unsigned m, double *result, unsigned n, const double *x, double *grad, void *data)
{
    sqctx *q = data;
    bool ok = ensure(q, x);
    if (q->run->done) nlopt_force_stop(q->opt);
    const double *c = ok ? q->e.c : q->ci, *jac = ok ? q->e.jac : q->jaci;
    for (unsigned i = 0; i < m; ++i) result[i] = -c[i];
    if (grad)
        for (size_t k = 0; k < (size_t)m * n; ++k) grad[k] = -jac[k];
}

cs_status csi_opt_slsqp(const cs_opt_problem *p, const cs_opt_def *def, double *z, cs_opt_report *rep,
                        cs_error *err)
{
    if (p->n > 1000000000) return cs_error_set(err, CS_ERR_INVALID, "optimizer: SLSQP takes at most 1e9 variables");
    size_t n = (size_t)p->n, m = (size_t)p->m, m1 = m ? m : 1;
    csi_opt_track t;
    cs_status st = csi_opt_track_init(&t, p->n, p->m, def->ftol_window, err);
    if (st != CS_OK) return st;
    csi_opt_run run;
    csi_opt_run_begin(&run, p, def, &t);
    sqctx q = {.run = &run, .p = p, .n = p->n, .m = p->m};
    st = csi_opt_cache_init(&q.e, p->n, p->m, err);
    q.zi = cs_calloc(n, sizeof(double));
    q.gi = cs_calloc(n, sizeof(double));
    q.ci = cs_calloc(m1, sizeof(double));
    q.jaci = cs_calloc(m1 * n, sizeof(double));
    double *tol = cs_malloc(m1 * sizeof(double)), *x = cs_malloc(n * sizeof(double));
    double *lb = cs_malloc(n * sizeof(double)), *ub = cs_malloc(n * sizeof(double));
    if (st != CS_OK) goto done;
    if (!q.zi || !q.gi || !q.ci || !q.jaci || !tol || !x || !lb || !ub) {
        st = cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory for SLSQP (n = %zu)", n);
        goto done;
    }
    for (size_t i = 0; i < m1; ++i) tol[i] = def->ctol;
    for (size_t j = 0; j < n; ++j) {
        lb[j] = p->lower ? p->lower[j] : -HUGE_VAL;
        ub[j] = p->upper ? p->upper[j] : HUGE_VAL;
        x[j] = fmin(fmax(z[j], lb[j]), ub[j]);
    }
    nlopt_result res = NLOPT_SUCCESS;
    for (int restarts = 0;; ++restarts) {
        q.opt = nlopt_create(NLOPT_LD_SLSQP, (unsigned)n);
        if (!q.opt) {
            st = cs_error_set(err, CS_ERR_NOMEM, "optimizer: NLopt could not create SLSQP");
            goto done;
        }
        bool ok = nlopt_set_min_objective(q.opt, objective, &q) > 0 && nlopt_set_lower_bounds(q.opt, lb) > 0 &&
                  nlopt_set_upper_bounds(q.opt, ub) > 0 && nlopt_set_ftol_rel(q.opt, 1e-15) > 0 &&
                  (!m || nlopt_add_inequality_mconstraint(q.opt, (unsigned)m, constraints, &q, tol) > 0);
        if (!ok) {
            nlopt_destroy(q.opt);
            st = cs_error_set(err, CS_ERR_BACKEND, "optimizer: NLopt refused the SLSQP setup");
            goto done;
        }
        double fmin;
        res = nlopt_optimize(q.opt, x, &fmin);
        nlopt_destroy(q.opt);
        q.opt = NULL;
        if (run.done || !q.restart) break;
        if (restarts + 1 >= def->max_failures) {
            csi_opt_stop(&run, CS_OPT_FAILED_EVALUATIONS, "SLSQP needed a gradient at a point that cannot be evaluated %d times (max_failures)", restarts + 1);
            break;
        }
        /* restart from the last iterate, served from its saved values */
        q.restart = false;
        q.have_it = false;
        memcpy(x, q.zi, n * sizeof(double));
        memcpy(q.e.x, q.zi, n * sizeof(double));
        memcpy(q.e.g, q.gi, n * sizeof(double));
        if (m) {
            memcpy(q.e.c, q.ci, m * sizeof(double));
            memcpy(q.e.jac, q.jaci, m * n * sizeof(double));
        }
        q.e.f = q.fi;
        q.e.cached = q.e.ok = true;
    }
    if (!run.done) {
        if (res == NLOPT_INVALID_ARGS || res == NLOPT_OUT_OF_MEMORY || res == NLOPT_FORCED_STOP || !t.have_best) {
            run.error = CS_ERR_BACKEND;
            csi_opt_stop(&run, CS_OPT_ERROR, "NLopt SLSQP failed (result %d)", (int)res);
        } else {
            double kkt = csi_opt_kkt_estimate(p, t.best_z, t.best_g, t.best_c, t.best_jac, def->ctol, t.work);
            if (kkt <= def->gtol && t.best_viol <= def->ctol)
                csi_opt_stop(&run, CS_OPT_CONVERGED, "SLSQP ended (result %d) at KKT residual %.3g <= gtol %g", (int)res, kkt, def->gtol);
            else if (t.consecutive > 0)
                csi_opt_stop(&run, CS_OPT_FAILED_EVALUATIONS, "SLSQP line search ended on points that cannot be evaluated (KKT residual %.3g)", kkt);
            else
                csi_opt_stop(&run, CS_OPT_STALLED, "SLSQP ended (result %d%s) at KKT residual %.3g > gtol %g", (int)res,
                             res == NLOPT_ROUNDOFF_LIMITED ? ", round-off limited" : "", kkt, def->gtol);
        }
    }
    st = csi_opt_finish(&run, q.iterations, NAN, z, rep, err);
done:
    csi_opt_cache_free(&q.e);
    cs_free(q.zi);
    cs_free(q.gi);
    cs_free(q.ci);
    cs_free(q.jaci);
    cs_free(tol);
    cs_free(x);
    cs_free(lb);
    cs_free(ub);
    csi_opt_track_free(&t);
    return st;
}
