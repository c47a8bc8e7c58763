/* The Ipopt backend (cshell/optimizer.h, CS_OPT_IPOPT): Ipopt 3.11's C interface with a limited-memory
 * Hessian (Wächter & Biegler 2006).
 *
 * Ipopt asks for f, ∇f, c and the Jacobian in separate calls, usually at the same point: one problem
 * evaluation computes them all and is cached on the point (new_x, and the point's bits). A point that
 * cannot be evaluated makes eval_f / eval_g return false, and Ipopt cuts its line-search step back.
 * The iteration callback gives the iterations to cs_opt_iteration_end (user callback, time limit,
 * relative decrease); the iterate it reports is the last point at which Ipopt asked for ∇f, which is
 * where each iteration starts (Ipopt 3.11's callback does not pass the iterate). No ipopt.opt is read
 * (option_file_name is set to the empty name), and its banner and output are silenced unless
 * verbosity ≥ 2. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include <coin/IpStdCInterface.h>

#include "optimize/opt_internal.h"

typedef struct ipctx {
    csi_opt_run *run;
    int64_t n;
    int m;
    csi_opt_cache e;
    /* the iterate: the last point whose gradient was asked for */
    bool have_it;
    double *zi, fi, *ci, *zprev;
    int64_t iterations;
} ipctx;

/* Evaluate at x unless x is the cached point (new_x is not needed: the point's bits decide); false
 * when x cannot be evaluated or the run stopped. */
static bool ensure(ipctx *q, const double *x, Bool new_x)
{
    (void)new_x;
    return csi_opt_cache_eval(q->run, &q->e, x);
}

static Bool eval_f(Index n, Number *x, Bool new_x, Number *obj, UserDataPtr ud)
{
    ipctx *q = ud;
    (void)n;
    if (!ensure(q, x, new_x)) return FALSE;
    *obj = q->e.f;
    return TRUE;
}

static Bool eval_grad_f(Index n, Number *x, Bool new_x, Number *grad, UserDataPtr ud)
{
    ipctx *q = ud;
    if (!ensure(q, x, new_x)) return FALSE;
    memcpy(grad, q->e.g, (size_t)n * sizeof(double));
    /* Ipopt asks for the gradient where an iteration starts: that is the iterate */
    if (q->have_it) memcpy(q->zprev, q->zi, (size_t)n * sizeof(double));
    memcpy(q->zi, x, (size_t)n * sizeof(double));
    if (q->m) memcpy(q->ci, q->e.c, (size_t)q->m * sizeof(double));
    q->fi = q->e.f;
    if (!q->have_it) memcpy(q->zprev, x, (size_t)n * sizeof(double));
    q->have_it = true;
    return TRUE;
}

static Bool eval_g(Index n, Number *x, Bool new_x, Index m, Number *g, UserDataPtr ud)
{
    ipctx *q = ud;
    (void)n;
    if (!ensure(q, x, new_x)) return FALSE;
    memcpy(g, q->e.c, (size_t)m * sizeof(double));
    return TRUE;
}

static Bool eval_jac_g(Index n, Number *x, Bool new_x, Index m, Index nele, Index *irow, Index *jcol,
                       Number *values, UserDataPtr ud)
{
    ipctx *q = ud;
    (void)nele;
    if (!values) { /* the dense structure */
        for (Index i = 0, k = 0; i < m; ++i)
            for (Index j = 0; j < n; ++j, ++k) {
                irow[k] = i;
                jcol[k] = j;
            }
        return TRUE;
    }
    if (!ensure(q, x, new_x)) return FALSE;
    memcpy(values, q->e.jac, (size_t)m * (size_t)n * sizeof(double));
    return TRUE;
}

/* No Hessian: Ipopt approximates it (hessian_approximation limited-memory). */
static Bool eval_h(Index n, Number *x, Bool new_x, Number obj_factor, Index m, Number *lambda, Bool new_lambda,
                   Index nele, Index *irow, Index *jcol, Number *values, UserDataPtr ud)
{
    (void)n, (void)x, (void)new_x, (void)obj_factor, (void)m, (void)lambda, (void)new_lambda, (void)nele;
    (void)irow, (void)jcol, (void)values, (void)ud;
    return FALSE;
}

static Bool intermediate(Index alg_mod, Index iter, Number obj, Number inf_pr, Number inf_du, Number mu,
                         Number d_norm, Number reg, Number alpha_du, Number alpha_pr, Index ls_trials,
                         UserDataPtr ud)
{
    ipctx *q = ud;
    (void)alg_mod, (void)obj, (void)inf_pr, (void)inf_du, (void)mu, (void)d_norm, (void)reg, (void)alpha_du;
    (void)alpha_pr, (void)ls_trials;
    if (q->run->done) return FALSE;
    if (iter == 0 || !q->have_it) return TRUE;
    q->iterations = iter;
    double st = 0;
    for (int64_t j = 0; j < q->n; ++j) st += (q->zi[j] - q->zprev[j]) * (q->zi[j] - q->zprev[j]);
    return csi_opt_iteration_end(q->run, iter, q->zi, q->fi, q->ci, sqrt(st), true) ? TRUE : FALSE;
}

/* What Ipopt's return code means here (when no stop rule of ours fired). */
static void classify(csi_opt_run *r, enum ApplicationReturnStatus rc, double kkt)
{
    const cs_opt_def *def = r->def;
    const csi_opt_track *t = r->t;
    switch (rc) {
    case Solve_Succeeded:
        csi_opt_stop(r, CS_OPT_CONVERGED, "Ipopt: optimal solution found (tol %g)", def->gtol);
        return;
    case Solved_To_Acceptable_Level:
        csi_opt_stop(r, CS_OPT_CONVERGED, "Ipopt: solved to its acceptable level (KKT residual %.3g)", kkt);
        return;
    case Feasible_Point_Found:
        csi_opt_stop(r, CS_OPT_CONVERGED, "Ipopt: feasible point found");
        return;
    case Search_Direction_Becomes_Too_Small:
        if (kkt <= def->gtol)
            csi_opt_stop(r, CS_OPT_CONVERGED, "Ipopt: search direction too small at KKT residual %.3g <= gtol %g", kkt, def->gtol);
        else
            csi_opt_stop(r, CS_OPT_STALLED, "Ipopt: search direction too small at KKT residual %.3g > gtol %g", kkt, def->gtol);
        return;
    case Maximum_Iterations_Exceeded:
        csi_opt_stop(r, CS_OPT_MAX_ITERATIONS, "max_iterations (%lld) reached", (long long)def->max_iterations);
        return;
    case Maximum_CpuTime_Exceeded:
        csi_opt_stop(r, CS_OPT_TIME_LIMIT, "time_limit (%g s) reached", def->time_limit);
        return;
    case Infeasible_Problem_Detected:
        csi_opt_stop(r, CS_OPT_STALLED, "Ipopt: converged to a point of local infeasibility");
        return;
    case Diverging_Iterates:
        csi_opt_stop(r, CS_OPT_STALLED, "Ipopt: iterates diverging");
        return;
    case Restoration_Failed:
    case Error_In_Step_Computation:
    case Invalid_Number_Detected:
        if (t->consecutive > 0 || rc == Invalid_Number_Detected)
            csi_opt_stop(r, CS_OPT_FAILED_EVALUATIONS, "Ipopt gave up (return code %d) after %lld trial points that could not be evaluated",
                         (int)rc, (long long)t->failed);
        else
            csi_opt_stop(r, CS_OPT_STALLED, "Ipopt: %s", rc == Restoration_Failed ? "restoration phase failed" : "error in the step computation");
        return;
    default:
        r->error = CS_ERR_BACKEND;
        csi_opt_stop(r, CS_OPT_ERROR, "Ipopt failed with return code %d", (int)rc);
        return;
    }
}

static bool set_str(IpoptProblem ip, const char *k, const char *v)
{
    char kb[64], vb[64];
    snprintf(kb, sizeof kb, "%s", k);
    snprintf(vb, sizeof vb, "%s", v);
    return AddIpoptStrOption(ip, kb, vb);
}

static bool set_num(IpoptProblem ip, const char *k, double v)
{
    char kb[64];
    snprintf(kb, sizeof kb, "%s", k);
    return AddIpoptNumOption(ip, kb, v);
}

static bool set_int(IpoptProblem ip, const char *k, int v)
{
    char kb[64];
    snprintf(kb, sizeof kb, "%s", k);
    return AddIpoptIntOption(ip, kb, v);
}

cs_status csi_opt_ipopt(const cs_opt_problem *p, const cs_opt_def *def, double *z, cs_opt_report *rep,
                        cs_error *err)
{
    if (p->n > 2000000000 || (p->m && (double)p->n * p->m > 2e9))
        return cs_error_set(err, CS_ERR_INVALID, "optimizer: Ipopt takes at most 2e9 variables and Jacobian entries");
    Index n = (Index)p->n, m = p->m;
    size_t nn = (size_t)n, mm = (size_t)m, m1 = mm ? mm : 1;
    csi_opt_track t;
    cs_status st = csi_opt_track_init(&t, p->n, p->m, def->ftol_window, err);
    if (st != CS_OK) return st;
    csi_opt_run run;
    csi_opt_run_begin(&run, p, def, &t);
    ipctx q = {.run = &run, .n = p->n, .m = p->m};
    st = csi_opt_cache_init(&q.e, p->n, p->m, err);
    q.zi = cs_calloc(nn, sizeof(double));
    q.zprev = cs_calloc(nn, sizeof(double));
    q.ci = cs_calloc(m1, sizeof(double));
    double *xl = cs_malloc(nn * sizeof(double)), *xu = cs_malloc(nn * sizeof(double));
    double *gl = cs_calloc(m1, sizeof(double)), *gu = cs_malloc(m1 * sizeof(double));
    double *x = cs_malloc(nn * sizeof(double));
    IpoptProblem ip = NULL;
    if (st != CS_OK) goto done;
    if (!q.zi || !q.zprev || !q.ci || !xl || !xu || !gl || !gu || !x) {
        st = cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory for Ipopt (n = %d)", n);
        goto done;
    }
    for (Index j = 0; j < n; ++j) {
        xl[j] = p->lower && isfinite(p->lower[j]) ? p->lower[j] : -2e19;
        xu[j] = p->upper && isfinite(p->upper[j]) ? p->upper[j] : 2e19;
        x[j] = fmin(fmax(z[j], xl[j]), xu[j]);
    }
    for (size_t i = 0; i < m1; ++i) gu[i] = 2e19;
    ip = CreateIpoptProblem(n, xl, xu, m, gl, gu, (Index)(mm * nn), 0, 0, eval_f, eval_g, eval_grad_f, eval_jac_g, eval_h);
    if (!ip) {
        st = cs_error_set(err, CS_ERR_BACKEND, "optimizer: Ipopt refused the problem (n = %d, m = %d)", n, m);
        goto done;
    }
    bool ok = set_str(ip, "option_file_name", "") && set_str(ip, "sb", "yes") &&
              set_int(ip, "print_level", def->verbosity >= 2 ? 5 : 0) &&
              set_str(ip, "hessian_approximation", "limited-memory") &&
              set_str(ip, "nlp_scaling_method", "none") && set_num(ip, "bound_relax_factor", 0) &&
              set_num(ip, "tol", def->gtol) && set_num(ip, "dual_inf_tol", def->gtol) &&
              set_num(ip, "constr_viol_tol", def->ctol) && set_num(ip, "compl_inf_tol", def->ctol) &&
              set_int(ip, "max_iter", def->max_iterations > 2000000000 ? 2000000000 : (int)def->max_iterations) &&
              SetIntermediateCallback(ip, intermediate);
    if (!ok) {
        st = cs_error_set(err, CS_ERR_BACKEND, "optimizer: Ipopt refused an option");
        goto done;
    }
    enum ApplicationReturnStatus rc = IpoptSolve(ip, x, NULL, NULL, NULL, NULL, NULL, &q);
    if (!run.done) {
        if (!t.have_best) {
            csi_opt_stop(&run, t.evals ? CS_OPT_FAILED_EVALUATIONS : CS_OPT_ERROR,
                         t.evals ? "the start point cannot be evaluated" : "Ipopt failed before evaluating (return code %d)", (int)rc);
            if (!t.evals) run.error = CS_ERR_BACKEND;
        } else {
            classify(&run, rc, csi_opt_kkt_estimate(p, t.best_z, t.best_g, t.best_c, t.best_jac, def->ctol, t.work));
        }
    }
    st = csi_opt_finish(&run, q.iterations, NAN, z, rep, err);
done:
    if (ip) FreeIpoptProblem(ip);
    csi_opt_cache_free(&q.e);
    cs_free(q.zi);
    cs_free(q.zprev);
    cs_free(q.ci);
    cs_free(xl);
    cs_free(xu);
    cs_free(gl);
    cs_free(gu);
    cs_free(x);
    csi_opt_track_free(&t);
    return st;
}
