/* The optimizer front end (cshell/optimizer.h): options, checks, the bookkeeping every backend shares
 * (counted evaluations, best point, stop rules, KKT measure, report) and the dispatch. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "optimize/opt_internal.h"

cs_opt_def cs_opt_def_default(void)
{
    cs_opt_def d;
    memset(&d, 0, sizeof d);
    d.method = CS_OPT_NEWTON_CG;
    d.max_iterations = 1000;
    d.time_limit = 0;
    d.ftol_rel = 0;
    d.ftol_window = 10;
    d.xtol = 0;
    d.gtol = 1e-6;
    d.ctol = 1e-6;
    d.verbosity = 0;
    d.radius0 = 1;
    d.radius_max = 1e4;
    d.lbfgs_memory = 10;
    d.cg_max_iterations = 0;
    d.penalty0 = 10;
    d.max_failures = 30;
    return d;
}

static const char *const method_names[] = {"newton-cg", "ipopt", "slsqp"};

const char *cs_opt_method_name(cs_opt_method method)
{
    return (unsigned)method < 3 ? method_names[method] : "unknown";
}

bool cs_opt_method_from_name(const char *name, cs_opt_method *out)
{
    for (int i = 0; name && i < 3; ++i)
        if (strcmp(name, method_names[i]) == 0) {
            *out = (cs_opt_method)i;
            return true;
        }
    return false;
}

const char *cs_opt_status_name(cs_opt_status status)
{
    static const char *const names[] = {"converged", "max_iterations", "time_limit", "stopped",
                                        "failed_evaluations", "stalled", "error"};
    return (unsigned)status < 7 ? names[status] : "unknown";
}

cs_status csi_opt_check(const cs_opt_problem *p, const cs_opt_def *def, cs_error *err)
{
    if (!p || !def) return cs_error_set(err, CS_ERR_INVALID, "optimizer: NULL problem or options");
    if (p->n < 1 || p->m < 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: n = %lld, m = %d (need n >= 1, m >= 0)", (long long)p->n, p->m);
    if (!p->eval) return cs_error_set(err, CS_ERR_INVALID, "optimizer: the problem has no eval callback");
    for (int64_t i = 0; i < p->n; ++i) {
        double lo = p->lower ? p->lower[i] : -INFINITY, hi = p->upper ? p->upper[i] : INFINITY;
        if (isnan(lo) || isnan(hi) || lo > hi || lo == INFINITY || hi == -INFINITY)
            return cs_error_set(err, CS_ERR_INVALID, "optimizer: bounds of variable %lld are [%g, %g]", (long long)i, lo, hi);
    }
    if ((unsigned)def->method > CS_OPT_SLSQP) return cs_error_set(err, CS_ERR_INVALID, "optimizer: unknown method %d", (int)def->method);
    if (def->max_iterations < 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: max_iterations %lld < 0", (long long)def->max_iterations);
    if (!isfinite(def->time_limit) || def->time_limit < 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: time_limit %g (need a finite value >= 0)", def->time_limit);
    if (!isfinite(def->ftol_rel) || def->ftol_rel < 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: ftol_rel %g (need >= 0)", def->ftol_rel);
    if (def->ftol_window < 1 || def->ftol_window > 100000) return cs_error_set(err, CS_ERR_INVALID, "optimizer: ftol_window %d (need 1..100000)", def->ftol_window);
    if (!isfinite(def->xtol) || def->xtol < 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: xtol %g (need >= 0)", def->xtol);
    if (!isfinite(def->gtol) || def->gtol <= 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: gtol %g (need > 0)", def->gtol);
    if (!isfinite(def->ctol) || def->ctol <= 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: ctol %g (need > 0)", def->ctol);
    if (!isfinite(def->radius0) || def->radius0 <= 0 || !isfinite(def->radius_max) || def->radius_max < def->radius0)
        return cs_error_set(err, CS_ERR_INVALID, "optimizer: radius0 %g, radius_max %g (need 0 < radius0 <= radius_max)", def->radius0, def->radius_max);
    if (def->lbfgs_memory < 1 || def->lbfgs_memory > 100) return cs_error_set(err, CS_ERR_INVALID, "optimizer: lbfgs_memory %d (need 1..100)", def->lbfgs_memory);
    if (def->cg_max_iterations < 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: cg_max_iterations %d < 0", def->cg_max_iterations);
    if (!isfinite(def->penalty0) || def->penalty0 <= 0) return cs_error_set(err, CS_ERR_INVALID, "optimizer: penalty0 %g (need > 0)", def->penalty0);
    if (def->max_failures < 1) return cs_error_set(err, CS_ERR_INVALID, "optimizer: max_failures %d (need >= 1)", def->max_failures);
    return CS_OK;
}

cs_status csi_opt_track_init(csi_opt_track *t, int64_t n, int m, int fwin, cs_error *err)
{
    memset(t, 0, sizeof *t);
    t->n = n;
    t->m = m;
    t->fwin = fwin;
    t->best_f = INFINITY;
    t->best_viol = INFINITY;
    size_t nn = (size_t)n, mm = (size_t)m;
    t->best_z = cs_calloc(nn, sizeof(double));
    t->best_g = cs_calloc(nn, sizeof(double));
    t->best_c = cs_calloc(mm ? mm : 1, sizeof(double));
    t->best_jac = cs_calloc(mm ? mm * nn : 1, sizeof(double));
    t->fhist = cs_calloc((size_t)fwin + 1, sizeof(double));
    t->work = cs_calloc(nn + mm * (mm + 3), sizeof(double));
    if (!t->best_z || !t->best_g || !t->best_c || !t->best_jac || !t->fhist || !t->work) {
        csi_opt_track_free(t);
        return cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory for %lld variables", (long long)n);
    }
    return CS_OK;
}

void csi_opt_track_free(csi_opt_track *t)
{
    if (!t) return;
    cs_free(t->best_z);
    cs_free(t->best_g);
    cs_free(t->best_c);
    cs_free(t->best_jac);
    cs_free(t->fhist);
    cs_free(t->work);
    memset(t, 0, sizeof *t);
}

cs_status csi_opt_cache_init(csi_opt_cache *q, int64_t n, int m, cs_error *err)
{
    memset(q, 0, sizeof *q);
    size_t nn = (size_t)n, m1 = m ? (size_t)m : 1;
    q->x = cs_calloc(nn, sizeof(double));
    q->g = cs_calloc(nn, sizeof(double));
    q->c = cs_calloc(m1, sizeof(double));
    q->jac = cs_calloc(m1 * nn, sizeof(double));
    if (!q->x || !q->g || !q->c || !q->jac) {
        csi_opt_cache_free(q);
        return cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory for %lld variables", (long long)n);
    }
    return CS_OK;
}

void csi_opt_cache_free(csi_opt_cache *q)
{
    cs_free(q->x);
    cs_free(q->g);
    cs_free(q->c);
    cs_free(q->jac);
    memset(q, 0, sizeof *q);
}

bool csi_opt_cache_eval(csi_opt_run *r, csi_opt_cache *q, const double *x)
{
    size_t n = (size_t)r->p->n;
    if (r->done) return false;
    /* the bits decide: a deterministic problem gives the same values at the same point */
    if (q->cached && memcmp(x, q->x, n * sizeof(double)) == 0) return q->ok;
    memcpy(q->x, x, n * sizeof(double));
    q->cached = true;
    q->ok = csi_opt_eval(r, x, &q->f, q->g, q->c, q->jac) == CS_OK;
    return q->ok;
}

void csi_opt_run_begin(csi_opt_run *r, const cs_opt_problem *p, const cs_opt_def *def, csi_opt_track *t)
{
    memset(r, 0, sizeof *r);
    r->p = p;
    r->def = def;
    r->t = t;
    r->t0 = cs_clock_seconds();
}

bool csi_opt_stop(csi_opt_run *r, cs_opt_status status, const char *fmt, ...)
{
    if (r->done) return false;
    r->done = true;
    r->status = status;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->message, sizeof r->message, fmt, ap);
    va_end(ap);
    return false;
}

double csi_opt_max_violation(int m, const double *c)
{
    double v = 0;
    for (int i = 0; i < m; ++i)
        if (-c[i] > v) v = -c[i];
    return v;
}

/* Feasible beats infeasible; then the lower objective, or the smaller violation. */
static bool better(const csi_opt_track *t, double ctol, double f, double viol)
{
    if (!t->have_best) return true;
    bool feas = viol <= ctol, best_feas = t->best_viol <= ctol;
    if (feas != best_feas) return feas;
    return feas ? f < t->best_f : viol < t->best_viol;
}

cs_status csi_opt_eval(csi_opt_run *r, const double *z, double *f, double *g, double *c, double *jac)
{
    const cs_opt_problem *p = r->p;
    csi_opt_track *t = r->t;
    size_t n = (size_t)p->n, m = (size_t)p->m;
    cs_error e;
    cs_error_clear(&e);
    ++t->evals;
    cs_status st = p->eval(p->ctx, z, f, g, m ? c : NULL, m ? jac : NULL, &e);
    if (st < 0) {
        r->error = st;
        csi_opt_stop(r, CS_OPT_ERROR, "evaluation %lld failed: %s", (long long)t->evals,
                     e.message[0] ? e.message : cs_status_name(st));
        return st;
    }
    if (st == CS_OK && !(isfinite(*f) && cs_all_finite(g, n) && cs_all_finite(c, m) && cs_all_finite(jac, m * n)))
        st = CS_NOT_CONVERGED;
    if (st != CS_OK) {
        ++t->failed;
        ++t->consecutive;
        return CS_NOT_CONVERGED;
    }
    t->consecutive = 0;
    double el = cs_clock_seconds() - r->t0;
    if (r->def->time_limit > 0 && el >= r->def->time_limit) /* the value is still used; the run stops */
        csi_opt_stop(r, CS_OPT_TIME_LIMIT, "time_limit (%g s) reached after %.3g s", r->def->time_limit, el);
    double viol = csi_opt_max_violation(p->m, c);
    if (better(t, r->def->ctol, *f, viol)) {
        t->have_best = true;
        t->best_f = *f;
        t->best_viol = viol;
        memcpy(t->best_z, z, n * sizeof(double));
        memcpy(t->best_g, g, n * sizeof(double));
        if (m) {
            memcpy(t->best_c, c, m * sizeof(double));
            memcpy(t->best_jac, jac, m * n * sizeof(double));
        }
    }
    return CS_OK;
}

bool csi_opt_iteration_end(csi_opt_run *r, int64_t iter, const double *z, double f, const double *c,
                           double step_norm, bool accepted)
{
    const cs_opt_def *def = r->def;
    const cs_opt_problem *p = r->p;
    csi_opt_track *t = r->t;
    double viol = csi_opt_max_violation(p->m, c);
    if (accepted) {
        t->fhist[t->nhist % (t->fwin + 1)] = viol <= def->ctol ? f : NAN;
        ++t->nhist;
    }
    if (def->verbosity >= 1)
        fprintf(stderr, "optimizer: %s iteration %lld f %.10e violation %.3e step %.3e evaluations %lld%s\n",
                cs_opt_method_name(def->method), (long long)iter, f, viol, step_norm, (long long)t->evals,
                accepted ? "" : " (rejected)");
    if (p->on_iteration) {
        cs_opt_iteration it = {.iteration = iter, .z = z, .f = f, .c = p->m ? c : NULL,
                               .max_violation = viol, .step_norm = step_norm, .evaluations = t->evals};
        if (!p->on_iteration(p->ctx, &it))
            return csi_opt_stop(r, CS_OPT_STOPPED, "stopped by the iteration callback after iteration %lld", (long long)iter);
    }
    if (iter >= def->max_iterations)
        return csi_opt_stop(r, CS_OPT_MAX_ITERATIONS, "max_iterations (%lld) reached", (long long)def->max_iterations);
    double el = cs_clock_seconds() - r->t0;
    if (def->time_limit > 0 && el >= def->time_limit)
        return csi_opt_stop(r, CS_OPT_TIME_LIMIT, "time_limit (%g s) reached after %.3g s", def->time_limit, el);
    if (def->ftol_rel > 0 && accepted && t->nhist > t->fwin) {
        int64_t w = t->fwin + 1;
        double fk = t->fhist[(t->nhist - 1) % w], f0 = t->fhist[t->nhist % w];
        bool all = true;
        for (int64_t i = 0; i < w; ++i) all = all && !isnan(t->fhist[i]);
        if (all && fabs(f0 - fk) <= def->ftol_rel * fmax(fabs(fk), 1e-300))
            return csi_opt_stop(r, CS_OPT_CONVERGED, "relative change of f over the last %d iterations %.3g <= ftol_rel %g",
                                t->fwin, fabs(f0 - fk) / fmax(fabs(fk), 1e-300), def->ftol_rel);
    }
    return true;
}

double csi_opt_projected_norm(int64_t n, const double *z, const double *lower, const double *upper,
                              const double *G)
{
    double nrm = 0;
    for (int64_t i = 0; i < n; ++i) {
        double y = z[i] - G[i];
        if (lower && y < lower[i]) y = lower[i];
        if (upper && y > upper[i]) y = upper[i];
        double d = fabs(y - z[i]);
        if (d > nrm) nrm = d;
    }
    return nrm;
}

/* Solve the k × k system A x = b in place by Gaussian elimination with partial pivoting (A row-major,
 * destroyed; x in b). False when singular. */
static bool small_solve(int k, double *A, double *b)
{
    for (int j = 0; j < k; ++j) {
        int piv = j;
        for (int i = j + 1; i < k; ++i)
            if (fabs(A[i * k + j]) > fabs(A[piv * k + j])) piv = i;
        if (!(fabs(A[piv * k + j]) > 0)) return false;
        if (piv != j) {
            for (int l = 0; l < k; ++l) {
                double s = A[j * k + l];
                A[j * k + l] = A[piv * k + l];
                A[piv * k + l] = s;
            }
            double s = b[j];
            b[j] = b[piv];
            b[piv] = s;
        }
        for (int i = j + 1; i < k; ++i) {
            double fct = A[i * k + j] / A[j * k + j];
            for (int l = j; l < k; ++l) A[i * k + l] -= fct * A[j * k + l];
            b[i] -= fct * b[j];
        }
    }
    for (int j = k - 1; j >= 0; --j) {
        for (int l = j + 1; l < k; ++l) b[j] -= A[j * k + l] * b[l];
        b[j] /= A[j * k + j];
    }
    return true;
}

double csi_opt_kkt_estimate(const cs_opt_problem *p, const double *z, const double *g, const double *c,
                            const double *jac, double ctol, double *work)
{
    int64_t n = p->n;
    int m = p->m;
    double *G = work, *lam = G + n, *sol = lam + m, *act = sol + m, *A = act + m;
    memcpy(G, g, (size_t)n * sizeof(double));
    for (int i = 0; i < m; ++i) {
        lam[i] = 0;
        act[i] = c[i] <= sqrt(ctol);
    }
    /* Active-set least squares: min ‖g − J_Aᵀλ‖ with λ ≥ 0, dropping the most negative multiplier
     * (or, on a singular system, the first constraint) until none is negative. */
    for (int round = 0; round <= m; ++round) {
        int k = 0;
        for (int i = 0; i < m; ++i) k += act[i] != 0;
        if (!k) break;
        for (int a = 0, ia = 0; a < m; ++a) {
            if (act[a] == 0) continue;
            const double *ja = jac + (size_t)a * n;
            double s = 0;
            for (int64_t j = 0; j < n; ++j) s += ja[j] * g[j];
            sol[ia] = s;
            for (int b = 0, ib = 0; b < m; ++b) {
                if (act[b] == 0) continue;
                const double *jb = jac + (size_t)b * n;
                double t = 0;
                for (int64_t j = 0; j < n; ++j) t += ja[j] * jb[j];
                A[ia * k + ib++] = t;
            }
            ++ia;
        }
        bool ok = small_solve(k, A, sol);
        int worst = -1;
        double wv = 0;
        for (int a = 0, ia = 0; a < m; ++a) {
            if (act[a] == 0) continue;
            if (!ok) {
                if (worst < 0) worst = a;
            } else if (sol[ia] < wv) {
                wv = sol[ia];
                worst = a;
            }
            ++ia;
        }
        if (worst < 0) {
            for (int a = 0, ia = 0; a < m; ++a)
                if (act[a] != 0) lam[a] = sol[ia++];
            break;
        }
        act[worst] = 0;
    }
    double compl = 0;
    for (int i = 0; i < m; ++i) {
        const double *ji = jac + (size_t)i * n;
        for (int64_t j = 0; j < n; ++j) G[j] -= lam[i] * ji[j];
        double cm = fabs(fmin(c[i], lam[i]));
        if (cm > compl) compl = cm;
    }
    return fmax(csi_opt_projected_norm(n, z, p->lower, p->upper, G), compl);
}

cs_status csi_opt_finish(csi_opt_run *r, int64_t iterations, double kkt, double *z, cs_opt_report *rep,
                         cs_error *err)
{
    const cs_opt_problem *p = r->p;
    csi_opt_track *t = r->t;
    memset(rep, 0, sizeof *rep);
    if (!r->done) csi_opt_stop(r, CS_OPT_STALLED, "the backend stopped without a reason");
    rep->status = r->status;
    snprintf(rep->message, sizeof rep->message, "%s", r->message);
    rep->iterations = iterations;
    rep->evaluations = t->evals;
    rep->failed_evaluations = t->failed;
    rep->f = t->have_best ? t->best_f : INFINITY;
    rep->max_violation = t->have_best ? t->best_viol : INFINITY;
    rep->feasible = t->have_best && t->best_viol <= r->def->ctol;
    rep->kkt = INFINITY;
    if (t->have_best) {
        memcpy(z, t->best_z, (size_t)p->n * sizeof(double));
        if (isnan(kkt)) kkt = csi_opt_kkt_estimate(p, t->best_z, t->best_g, t->best_c, t->best_jac, r->def->ctol, t->work);
        rep->kkt = kkt;
    }
    rep->seconds = cs_clock_seconds() - r->t0;
    if (r->def->verbosity >= 1)
        fprintf(stderr, "optimizer: %s %s: %s (f %.17g, kkt %.3e, %lld iterations, %lld evaluations)\n",
                cs_opt_method_name(r->def->method), cs_opt_status_name(rep->status), rep->message, rep->f,
                rep->kkt, (long long)rep->iterations, (long long)rep->evaluations);
    if (rep->status == CS_OPT_CONVERGED) return CS_OK;
    if (rep->status == CS_OPT_ERROR)
        return cs_error_set(err, r->error < 0 ? r->error : CS_ERR_BACKEND, "optimizer: %s", rep->message);
    return cs_error_set(err, CS_NOT_CONVERGED, "optimizer: %s", rep->message);
}

cs_status cs_opt_minimize(const cs_opt_problem *p, const cs_opt_def *def, double *z, cs_opt_report *report,
                          cs_error *err)
{
    CS_ASSERT(report && z);
    memset(report, 0, sizeof *report);
    report->status = CS_OPT_ERROR;
    cs_status st = csi_opt_check(p, def, err);
    if (st != CS_OK) return st;
    if (!cs_all_finite(z, (size_t)p->n)) return cs_error_set(err, CS_ERR_INVALID, "optimizer: the start point is not finite");
    switch (def->method) {
    case CS_OPT_IPOPT: return csi_opt_ipopt(p, def, z, report, err);
    case CS_OPT_SLSQP: return csi_opt_slsqp(p, def, z, report, err);
    case CS_OPT_NEWTON_CG: break;
    }
    cs_opt_state *s = NULL;
    st = cs_opt_state_create(p, def, z, &s, err);
    if (st != CS_OK) return st;
    st = cs_opt_state_run(s, p, def, z, report, err);
    cs_opt_state_destroy(&s);
    return st;
}
