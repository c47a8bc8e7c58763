/* Tests of the optimizer layer (cshell/optimizer.h): each backend on Rosenbrock (2 and 100
 * variables), an ill-conditioned quadratic (condition 1e6), a constraint active at the solution
 * (inside and outside a circle, against the closed-form KKT point), bounds, a region where the
 * evaluation fails, the stop rules, and the bitwise resume of Newton–CG. The last test prints the
 * iterations and evaluations per backend (docs/optimize.md, "Optimizer backends"). */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cshell/optimizer.h"

#define NMAX 100

typedef enum kind { ROSEN, QUAD, CIRCLE_IN, CIRCLE_OUT, FAILING } kind;

/* Context of every test problem. */
typedef struct tprob {
    kind k;
    int64_t n;
    double xstar[NMAX];           /* the known minimizer or KKT point */
    double q[3][NMAX];            /* QUAD: Householder vectors (unit), Q = H0 H1 H2 */
    double d[NMAX];               /* QUAD: eigenvalues */
    double sleep_s;               /* seconds per evaluation (slow objective) */
    int stop_at;                  /* the callback returns false at this iteration (0: never) */
    int error_at;                 /* eval returns an error at this evaluation (0: never) */
    int evals;
    int64_t iters_seen;
    /* recorded iterates (resume test) */
    double *trace;
    int64_t trace_cap, trace_len;
} tprob;

/* y = H x for the Householder reflection H = I − 2 u uᵀ. */
static void householder(int64_t n, const double *u, double *x)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += u[i] * x[i];
    for (int64_t i = 0; i < n; ++i) x[i] -= 2 * s * u[i];
}

/* out = Q D Qᵀ v (the quadratic's Hessian). */
static void quad_apply(const tprob *t, const double *v, double *out)
{
    int64_t n = t->n;
    double w[NMAX];
    memcpy(w, v, (size_t)n * sizeof(double));
    for (int k = 2; k >= 0; --k) householder(n, t->q[k], w); /* Q v, Q = H0 H1 H2 */
    for (int64_t i = 0; i < n; ++i) w[i] *= t->d[i];
    for (int k = 0; k < 3; ++k) householder(n, t->q[k], w); /* Qᵀ D Q v */
    memcpy(out, w, (size_t)n * sizeof(double));
}

static cs_status t_eval(void *ctx, const double *z, double *f, double *g, double *c, double *jac, cs_error *err)
{
    tprob *t = ctx;
    int64_t n = t->n;
    ++t->evals;
    if (t->error_at && t->evals == t->error_at) return cs_error_set(err, CS_ERR_NUMERIC, "equilibrium exploded at evaluation %d", t->evals);
    if (t->sleep_s > 0) {
        struct timespec ts = {0, (long)(t->sleep_s * 1e9)};
        nanosleep(&ts, NULL);
    }
    switch (t->k) {
    case ROSEN: /* extended Rosenbrock: independent pairs */
        *f = 0;
        for (int64_t i = 0; i + 1 < n; i += 2) {
            double a = z[i + 1] - z[i] * z[i], b = 1 - z[i];
            *f += 100 * a * a + b * b;
            if (g) {
                g[i] = -400 * z[i] * a - 2 * b;
                g[i + 1] = 200 * a;
            }
        }
        break;
    case QUAD: {
        double r[NMAX], h[NMAX];
        for (int64_t i = 0; i < n; ++i) r[i] = z[i] - t->xstar[i];
        quad_apply(t, r, h);
        *f = 0;
        for (int64_t i = 0; i < n; ++i) *f += 0.5 * r[i] * h[i];
        if (g) memcpy(g, h, (size_t)n * sizeof(double));
        break;
    }
    case CIRCLE_IN: /* min (x−2)² + (y−1)², 1 − x² − y² ≥ 0 */
    case CIRCLE_OUT: { /* min (x−0.2)² + (y−0.1)², x² + y² − 1 ≥ 0 */
        double ax = t->k == CIRCLE_IN ? 2 : 0.2, ay = t->k == CIRCLE_IN ? 1 : 0.1, sg = t->k == CIRCLE_IN ? -1 : 1;
        *f = (z[0] - ax) * (z[0] - ax) + (z[1] - ay) * (z[1] - ay);
        if (g) {
            g[0] = 2 * (z[0] - ax);
            g[1] = 2 * (z[1] - ay);
        }
        if (c) c[0] = sg * (z[0] * z[0] + z[1] * z[1] - 1);
        if (jac) {
            jac[0] = sg * 2 * z[0];
            jac[1] = sg * 2 * z[1];
        }
        break;
    }
    case FAILING: /* √(1 + (x−4)²) + √(1 + (y−1)²), cannot be evaluated for x > 4.5 */
        if (z[0] > 4.5) return CS_NOT_CONVERGED;
        *f = sqrt(1 + (z[0] - 4) * (z[0] - 4)) + sqrt(1 + (z[1] - 1) * (z[1] - 1));
        if (g) {
            g[0] = (z[0] - 4) / sqrt(1 + (z[0] - 4) * (z[0] - 4));
            g[1] = (z[1] - 1) / sqrt(1 + (z[1] - 1) * (z[1] - 1));
        }
        break;
    }
    return CS_OK;
}

static cs_status t_hvp(void *ctx, const double *z, const double *v, double *out, cs_error *err)
{
    tprob *t = ctx;
    (void)err;
    int64_t n = t->n;
    switch (t->k) {
    case ROSEN:
        for (int64_t i = 0; i + 1 < n; i += 2) {
            double hxx = 1200 * z[i] * z[i] - 400 * z[i + 1] + 2, hxy = -400 * z[i];
            out[i] = hxx * v[i] + hxy * v[i + 1];
            out[i + 1] = hxy * v[i] + 200 * v[i + 1];
        }
        break;
    case QUAD: quad_apply(t, v, out); break;
    case CIRCLE_IN:
    case CIRCLE_OUT:
        out[0] = 2 * v[0];
        out[1] = 2 * v[1];
        break;
    case FAILING: {
        double sx = 1 + (z[0] - 4) * (z[0] - 4), sy = 1 + (z[1] - 1) * (z[1] - 1);
        out[0] = v[0] / (sx * sqrt(sx));
        out[1] = v[1] / (sy * sqrt(sy));
        break;
    }
    }
    return CS_OK;
}

static bool t_iter(void *ctx, const cs_opt_iteration *it)
{
    tprob *t = ctx;
    t->iters_seen = it->iteration;
    if (t->trace && t->trace_len < t->trace_cap) {
        memcpy(t->trace + t->trace_len * t->n, it->z, (size_t)t->n * sizeof(double));
        ++t->trace_len;
    }
    return !(t->stop_at && it->iteration >= t->stop_at);
}

static tprob make(kind k, int64_t n)
{
    tprob t;
    memset(&t, 0, sizeof t);
    t.k = k;
    t.n = n;
    for (int64_t i = 0; i < n; ++i) t.xstar[i] = 1; /* Rosenbrock */
    if (k == CIRCLE_IN || k == CIRCLE_OUT) { /* the nearest point of the unit circle to a */
        double ax = k == CIRCLE_IN ? 2 : 0.2, ay = k == CIRCLE_IN ? 1 : 0.1, r = sqrt(ax * ax + ay * ay);
        t.xstar[0] = ax / r;
        t.xstar[1] = ay / r;
    }
    if (k == FAILING) {
        t.xstar[0] = 4;
        t.xstar[1] = 1;
    }
    if (k == QUAD) {
        cs_test_rng rng = {0x9e3779b97f4a7c15ULL};
        for (int j = 0; j < 3; ++j) {
            double s = 0;
            for (int64_t i = 0; i < n; ++i) {
                t.q[j][i] = cs_test_uniform(&rng, -1, 1);
                s += t.q[j][i] * t.q[j][i];
            }
            for (int64_t i = 0; i < n; ++i) t.q[j][i] /= sqrt(s);
        }
        for (int64_t i = 0; i < n; ++i) {
            t.d[i] = pow(10, 6.0 * (double)i / (double)(n - 1)); /* condition number 1e6 */
            t.xstar[i] = 1 + 0.5 * sin((double)i);
        }
    }
    return t;
}

static cs_opt_problem problem(tprob *t, int m, bool hvp)
{
    cs_opt_problem p = {.n = t->n, .m = m, .ctx = t, .eval = t_eval, .hvp = hvp ? t_hvp : NULL, .on_iteration = t_iter};
    return p;
}

/* ---- the comparison table -------------------------------------------------------------------- */

typedef struct row {
    char problem[40];
    char method[24];
    cs_opt_status status;
    int64_t iterations, evaluations, failed;
    double error;
} row;

static row rows[128];
static int nrows;

static const char *label(cs_opt_method m, bool hvp)
{
    if (m == CS_OPT_NEWTON_CG) return hvp ? "newton-cg (HVP)" : "newton-cg (L-BFGS)";
    return cs_opt_method_name(m);
}

/* Relative distance of z to the problem's known minimizer or KKT point. */
static double err_xstar(const double *z, const tprob *t)
{
    return cs_test_rel_err(z, t->xstar, (size_t)t->n, 1);
}

/* Run p with method (other options from def), record the row, return the report. */
static cs_opt_report run(const char *name, cs_opt_method method, const cs_opt_problem *p, cs_opt_def def,
                         double *z, double err_of(const double *z, const tprob *t))
{
    def.method = method;
    cs_opt_report r;
    cs_error e;
    cs_status st = cs_opt_minimize(p, &def, z, &r, &e);
    double er = err_of ? err_of(z, p->ctx) : NAN;
    printf("    %-22s %-20s %-18s it %5lld ev %5lld fail %3lld err %.2e kkt %.2e  %s\n", name,
           label(method, p->hvp != NULL), cs_opt_status_name(r.status), (long long)r.iterations,
           (long long)r.evaluations, (long long)r.failed_evaluations, er, r.kkt, r.message);
    assert_int_equal(st == CS_OK, r.status == CS_OPT_CONVERGED);
    if (nrows < 128) {
        row *w = &rows[nrows++];
        snprintf(w->problem, sizeof w->problem, "%s", name);
        snprintf(w->method, sizeof w->method, "%s", label(method, p->hvp != NULL));
        w->status = r.status;
        w->iterations = r.iterations;
        w->evaluations = r.evaluations;
        w->failed = r.failed_evaluations;
        w->error = er;
    }
    return r;
}

static void rosen_start(double *z, int64_t n)
{
    for (int64_t i = 0; i < n; ++i) z[i] = i % 2 ? 1 : -1.2;
}

static const cs_opt_method methods[] = {CS_OPT_NEWTON_CG, CS_OPT_IPOPT, CS_OPT_SLSQP};

/* (a) Rosenbrock in 2 and 100 variables: every backend reaches (1, ..., 1). */
static void optimizer_rosenbrock(void **state)
{
    (void)state;
    for (int sz = 0; sz < 2; ++sz) {
        int64_t n = sz ? 100 : 2;
        for (int mi = 0; mi < 4; ++mi) {
            cs_opt_method m = mi < 2 ? CS_OPT_NEWTON_CG : methods[mi - 1];
            tprob t = make(ROSEN, n);
            cs_opt_problem p = problem(&t, 0, mi == 0);
            cs_opt_def def = cs_opt_def_default();
            def.gtol = 1e-8;
            double z[NMAX];
            rosen_start(z, n);
            cs_opt_report r = run(sz ? "rosenbrock-100" : "rosenbrock-2", m, &p, def, z, err_xstar);
            assert_int_equal(r.status, CS_OPT_CONVERGED);
            CS_CHECK_REL("distance to the minimizer", err_xstar(z, &t), 1e-8);
            assert_true(r.kkt <= 10 * def.gtol);
            assert_true(r.f <= 1e-12);
            assert_int_equal(t.evals, r.evaluations);
        }
    }
}

/* (b) A convex quadratic with condition number 1e6 in 50 variables (a rotated diagonal, eigenvalues
 * 1 .. 1e6). Newton–CG with the exact HVP reaches gtol 1e-9; the quasi-Newton methods get gtol 1e-5
 * (a relative gradient of 1e-11): limited-memory models need thousands of iterations here (Newton–CG's
 * L-BFGS about 6400; Ipopt's about 10000, 7 ms of its own each, so it gets 1000 and is checked
 * where it stands then), dense BFGS (SLSQP) about a hundred. */
static void optimizer_ill_conditioned_quadratic(void **state)
{
    (void)state;
    const double tol[4] = {1e-10, 1e-6, 0.3, 1e-7};
    for (int mi = 0; mi < 4; ++mi) {
        cs_opt_method m = mi < 2 ? CS_OPT_NEWTON_CG : methods[mi - 1];
        tprob t = make(QUAD, 50);
        cs_opt_problem p = problem(&t, 0, mi == 0);
        cs_opt_def def = cs_opt_def_default();
        def.gtol = mi == 0 ? 1e-9 : 1e-5;
        def.max_iterations = m == CS_OPT_IPOPT ? 1000 : 20000;
        double z[NMAX] = {0};
        cs_opt_report r = run("quadratic-cond1e6", m, &p, def, z, err_xstar);
        CS_CHECK_REL("distance to the minimizer", err_xstar(z, &t), tol[mi]);
        if (m == CS_OPT_IPOPT) {
            assert_int_equal(r.status, CS_OPT_MAX_ITERATIONS);
            continue;
        }
        assert_int_equal(r.status, CS_OPT_CONVERGED);
        assert_true(r.kkt <= 10 * def.gtol);
    }
}

/* (c) One nonlinear inequality active at the solution: inside the unit circle (convex feasible set,
 * λ = √5 − 1) and outside it (nonconvex, λ = 1 − |a|). */
static void optimizer_circle_constraint(void **state)
{
    (void)state;
    for (int side = 0; side < 2; ++side)
        for (int mi = 0; mi < 4; ++mi) {
            cs_opt_method m = mi < 2 ? CS_OPT_NEWTON_CG : methods[mi - 1];
            tprob t = make(side ? CIRCLE_OUT : CIRCLE_IN, 2);
            cs_opt_problem p = problem(&t, 1, mi == 0);
            cs_opt_def def = cs_opt_def_default();
            def.gtol = 1e-8;
            def.ctol = 1e-9;
            double z[2] = {side ? 0.3 : 0.1, side ? -0.8 : -0.2};
            if (side) z[0] = 1.5, z[1] = -1.0; /* start outside for the nonconvex case */
            cs_opt_report r = run(side ? "circle-outside" : "circle-inside", m, &p, def, z, err_xstar);
            assert_int_equal(r.status, CS_OPT_CONVERGED);
            assert_true(r.feasible);
            CS_CHECK_REL("distance to the KKT point", err_xstar(z, &t), 1e-8);
            assert_true(r.kkt <= 10 * def.gtol && r.max_violation <= def.ctol);
        }
}

/* (d) Bounds: Rosenbrock on [−2, 0.5] × [−1, 2], minimizer (0.5, 0.25) with x at its upper bound. */
static void optimizer_bounds(void **state)
{
    (void)state;
    const double lo[2] = {-2, -1}, hi[2] = {0.5, 2};
    for (int mi = 0; mi < 4; ++mi) {
        cs_opt_method m = mi < 2 ? CS_OPT_NEWTON_CG : methods[mi - 1];
        tprob t = make(ROSEN, 2);
        t.xstar[0] = 0.5;
        t.xstar[1] = 0.25;
        cs_opt_problem p = problem(&t, 0, mi == 0);
        p.lower = lo;
        p.upper = hi;
        cs_opt_def def = cs_opt_def_default();
        def.gtol = 1e-8;
        double z[2] = {-1.2, 1};
        cs_opt_report r = run("rosenbrock-2-bounds", m, &p, def, z, err_xstar);
        assert_int_equal(r.status, CS_OPT_CONVERGED);
        CS_CHECK_REL("distance to the bounded minimizer", err_xstar(z, &t), 1e-9);
        assert_true(r.kkt <= 10 * def.gtol);
        assert_true(z[0] <= 0.5 && z[1] >= -1);
    }
}

/* (e) The evaluation fails for x > 4.5, just past the minimizer (4, 1) where the long steps of a
 * nearly linear objective land: each backend must see failures, recover and converge. */
static void optimizer_failed_evaluations_recover(void **state)
{
    (void)state;
    for (int mi = 0; mi < 4; ++mi) {
        cs_opt_method m = mi < 2 ? CS_OPT_NEWTON_CG : methods[mi - 1];
        tprob t = make(FAILING, 2);
        cs_opt_problem p = problem(&t, 0, mi == 0);
        cs_opt_def def = cs_opt_def_default();
        def.gtol = 1e-8;
        def.radius0 = 10; /* a first step far into the failing region */
        double z[2] = {0, 0};
        cs_opt_report r = run("failing-region", m, &p, def, z, err_xstar);
        assert_int_equal(r.status, CS_OPT_CONVERGED);
        assert_true(r.failed_evaluations >= 1);
        CS_CHECK_REL("distance to the minimizer", err_xstar(z, &t), 5e-9);
    }
}

/* The start point itself cannot be evaluated: a clear status, z unchanged. */
static void optimizer_failed_start(void **state)
{
    (void)state;
    for (int mi = 0; mi < 3; ++mi) {
        tprob t = make(FAILING, 2);
        cs_opt_problem p = problem(&t, 0, false);
        cs_opt_def def = cs_opt_def_default();
        def.method = methods[mi];
        double z[2] = {5, 0};
        cs_opt_report r;
        cs_error e;
        assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_NOT_CONVERGED);
        assert_int_equal(r.status, CS_OPT_FAILED_EVALUATIONS);
        assert_non_null(strstr(r.message, "start point"));
        assert_true(z[0] == 5 && z[1] == 0);
    }
}

/* (f) Stop rules: max_iterations, time_limit on a slow objective, the callback, ftol_rel; an
 * evaluation error stops with CS_OPT_ERROR and the problem's message. */
static void optimizer_stop_rules(void **state)
{
    (void)state;
    for (int mi = 0; mi < 3; ++mi) {
        cs_opt_method m = methods[mi];
        cs_opt_def def = cs_opt_def_default();
        def.method = m;
        cs_opt_report r;
        cs_error e;
        double z[NMAX];

        tprob t = make(ROSEN, 2);
        cs_opt_problem p = problem(&t, 0, false);
        rosen_start(z, 2);
        def.max_iterations = 3;
        assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_NOT_CONVERGED);
        printf("    %-10s max_iterations: %s (%lld iterations)\n", cs_opt_method_name(m), r.message, (long long)r.iterations);
        assert_int_equal(r.status, CS_OPT_MAX_ITERATIONS);
        assert_int_equal(r.iterations, 3);
        assert_non_null(strstr(r.message, "max_iterations"));
        def.max_iterations = 1000;

        t = make(ROSEN, 2);
        t.sleep_s = 0.02;
        rosen_start(z, 2);
        def.time_limit = 0.15;
        assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_NOT_CONVERGED);
        printf("    %-10s time_limit: %s (%.3f s, %lld evaluations)\n", cs_opt_method_name(m), r.message, r.seconds, (long long)r.evaluations);
        assert_int_equal(r.status, CS_OPT_TIME_LIMIT);
        /* it stops at the end of the iteration that passes the limit: soon after 0.15 s, not at the
         * end of the 1000-iteration budget (20 s of evaluations); the bound leaves room for a loaded
         * machine and sanitizers */
        assert_true(r.seconds >= 0.15 && r.seconds < 5);
        def.time_limit = 0;

        t = make(ROSEN, 2);
        t.stop_at = 2;
        rosen_start(z, 2);
        assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_NOT_CONVERGED);
        printf("    %-10s callback: %s\n", cs_opt_method_name(m), r.message);
        assert_int_equal(r.status, CS_OPT_STOPPED);
        assert_int_equal(r.iterations, 2);
        assert_int_equal(t.iters_seen, 2);

        t = make(FAILING, 2); /* f* = 2, reached at a linear rate by the quasi-Newton methods */
        p = problem(&t, 0, false);
        memset(z, 0, sizeof z);
        def.ftol_rel = 1e-6;
        def.ftol_window = 3;
        def.gtol = 1e-14;
        assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_OK);
        printf("    %-10s ftol_rel: %s (%lld iterations)\n", cs_opt_method_name(m), r.message, (long long)r.iterations);
        assert_int_equal(r.status, CS_OPT_CONVERGED);
        assert_non_null(strstr(r.message, "relative change"));
        def.ftol_rel = 0;
        def.gtol = 1e-6;

        t = make(ROSEN, 2);
        p = problem(&t, 0, false);
        t.error_at = 4;
        rosen_start(z, 2);
        assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_ERR_NUMERIC);
        assert_int_equal(r.status, CS_OPT_ERROR);
        assert_non_null(strstr(e.message, "equilibrium exploded at evaluation 4"));
        assert_int_equal(t.evals, 4);
    }
}

/* Rosenbrock's function plus 1e-9 sin(1e6 z0), with Rosenbrock's gradient only: noise at the 1e-9
 * level that the gradient does not see (an objective computed to a tolerance, an exact adjoint
 * gradient). Near the minimum (1, 1) the noise decides every step's ratio. */
static cs_status noisy_eval(void *ctx, const double *z, double *f, double *g, double *c, double *jac, cs_error *err)
{
    (void)ctx, (void)c, (void)jac, (void)err;
    double u = z[1] - z[0] * z[0];
    *f = 100 * u * u + (1 - z[0]) * (1 - z[0]) + 1e-9 * sin(1e6 * z[0]);
    if (g) g[0] = -400 * z[0] * u - 2 * (1 - z[0]), g[1] = 200 * u;
    return CS_OK;
}

/* xtol: Newton–CG stops (converged) once rejected steps have shrunk the trust radius below xtol;
 * without it the same run ends only when the radius collapses (stalled) or at the budget. */
static void optimizer_xtol(void **state)
{
    (void)state;
    cs_opt_problem p = {.n = 2, .m = 0, .eval = noisy_eval};
    cs_opt_def def = cs_opt_def_default();
    cs_opt_report r;
    cs_error e;
    double z[2] = {-1.2, 1};
    def.xtol = 1e-6, def.gtol = 1e-12;
    cs_status st = cs_opt_minimize(&p, &def, z, &r, &e);
    printf("    xtol 1e-6: %s after %lld iterations, |z - z*| = %.2e\n", r.message, (long long)r.iterations,
           hypot(z[0] - 1, z[1] - 1));
    assert_int_equal(st, CS_OK);
    assert_int_equal(r.status, CS_OPT_CONVERGED);
    assert_non_null(strstr(r.message, "xtol"));
    assert_true(hypot(z[0] - 1, z[1] - 1) < 1e-3);
    int64_t with = r.iterations;
    z[0] = -1.2, z[1] = 1, def.xtol = 0;
    st = cs_opt_minimize(&p, &def, z, &r, &e);
    printf("    xtol off: %s after %lld iterations\n", r.message, (long long)r.iterations);
    assert_true(r.status != CS_OPT_CONVERGED && r.iterations > with);
    def.xtol = -1;
    assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_ERR_INVALID);
}

/* Ipopt reads no ipopt.opt from the working directory (one there would stop it after an iteration). */
static void optimizer_ipopt_ignores_option_file(void **state)
{
    (void)state;
    char cwd[4096], dir[] = "/tmp/cshell_ipopt_XXXXXX";
    assert_non_null(getcwd(cwd, sizeof cwd));
    assert_non_null(mkdtemp(dir));
    assert_int_equal(chdir(dir), 0);
    FILE *fp = fopen("ipopt.opt", "w");
    assert_non_null(fp);
    fputs("max_iter 1\nprint_level 12\n", fp);
    fclose(fp);
    tprob t = make(ROSEN, 2);
    cs_opt_problem p = problem(&t, 0, false);
    cs_opt_def def = cs_opt_def_default();
    def.method = CS_OPT_IPOPT;
    double z[2] = {-1.2, 1};
    cs_opt_report r;
    cs_error e;
    cs_status st = cs_opt_minimize(&p, &def, z, &r, &e);
    remove("ipopt.opt");
    assert_int_equal(chdir(cwd), 0);
    rmdir(dir);
    assert_int_equal(st, CS_OK);
    assert_true(r.iterations > 1);
}

/* Invalid problems and options are refused with a message. */
static void optimizer_rejects_invalid_input(void **state)
{
    (void)state;
    tprob t = make(ROSEN, 2);
    cs_opt_problem p = problem(&t, 0, false);
    cs_opt_def def = cs_opt_def_default();
    double z[2] = {0, 0};
    cs_opt_report r;
    cs_error e;
    const double lo[2] = {1, 0}, hi[2] = {0, 1};
    p.lower = lo;
    p.upper = hi;
    assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_ERR_INVALID);
    assert_non_null(strstr(e.message, "bounds of variable 0"));
    p.lower = p.upper = NULL;
    def.gtol = -1;
    assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_ERR_INVALID);
    assert_non_null(strstr(e.message, "gtol"));
    def = cs_opt_def_default();
    z[0] = NAN;
    assert_int_equal(cs_opt_minimize(&p, &def, z, &r, &e), CS_ERR_INVALID);
    assert_int_equal(r.status, CS_OPT_ERROR);
    cs_opt_method mm;
    assert_true(cs_opt_method_from_name("slsqp", &mm) && mm == CS_OPT_SLSQP);
    assert_false(cs_opt_method_from_name("lbfgsb", &mm));
}

/* (g) Newton–CG resumed after k iterations from a saved state gives bitwise the same iterates and
 * final state as the uninterrupted run (L-BFGS pairs, augmented-Lagrangian multipliers, HVP). */
static void resume_case(kind k, int64_t n, int m, bool hvp, int64_t stop_k, int64_t total)
{
    cs_opt_def def = cs_opt_def_default();
    def.max_iterations = total;
    def.gtol = 1e-12;
    def.ctol = 1e-12;
    double z0[NMAX], zout[NMAX];
    if (k == ROSEN) rosen_start(z0, n);
    else z0[0] = 0.1, z0[1] = -0.2;
    cs_error e;
    cs_opt_report r;
    /* uninterrupted */
    tprob a = make(k, n);
    a.trace = malloc((size_t)(total * n) * sizeof(double));
    a.trace_cap = total;
    cs_opt_problem pa = problem(&a, m, hvp);
    cs_opt_state *s = NULL;
    assert_int_equal(cs_opt_state_create(&pa, &def, z0, &s, &e), CS_OK);
    cs_opt_state_run(s, &pa, &def, zout, &r, &e);
    int64_t full_iters = r.iterations;
    unsigned char *buf_a = NULL, *buf_b = NULL;
    size_t size_a = 0, size_b = 0;
    assert_int_equal(cs_opt_state_save(s, &buf_a, &size_a, &e), CS_OK);
    cs_opt_state_destroy(&s);
    assert_null(s);
    /* stopped after stop_k, saved, loaded, resumed */
    tprob b = make(k, n);
    b.trace = malloc((size_t)(total * n) * sizeof(double));
    b.trace_cap = total;
    cs_opt_problem pb = problem(&b, m, hvp);
    cs_opt_def d1 = def;
    d1.max_iterations = stop_k;
    assert_int_equal(cs_opt_state_create(&pb, &d1, z0, &s, &e), CS_OK);
    assert_int_equal(cs_opt_state_run(s, &pb, &d1, zout, &r, &e), CS_NOT_CONVERGED);
    assert_int_equal(r.status, CS_OPT_MAX_ITERATIONS);
    unsigned char *mid = NULL;
    size_t mid_size = 0;
    assert_int_equal(cs_opt_state_save(s, &mid, &mid_size, &e), CS_OK);
    cs_opt_state_destroy(&s);
    /* a truncated or altered buffer is refused */
    assert_int_equal(cs_opt_state_load(mid, mid_size - 8, &s, &e), CS_ERR_PARSE);
    assert_null(s);
    mid[0] = 'X';
    assert_int_equal(cs_opt_state_load(mid, mid_size, &s, &e), CS_ERR_PARSE);
    mid[0] = 'C';
    assert_int_equal(cs_opt_state_load(mid, mid_size, &s, &e), CS_OK);
    cs_free(mid);
    int evals_before = b.evals;
    cs_opt_state_run(s, &pb, &def, zout, &r, &e);
    assert_int_equal(r.iterations, full_iters);
    assert_int_equal(b.evals, a.evals); /* the resumed run did not re-evaluate its iterate */
    assert_true(b.evals > evals_before);
    assert_int_equal(cs_opt_state_save(s, &buf_b, &size_b, &e), CS_OK);
    cs_opt_state_destroy(&s);
    assert_int_equal(a.trace_len, b.trace_len);
    assert_true(a.trace_len > stop_k);
    assert_memory_equal(a.trace, b.trace, (size_t)(a.trace_len * n) * sizeof(double));
    assert_int_equal(size_a, size_b);
    assert_memory_equal(buf_a, buf_b, size_a);
    printf("    resume %-12s n %3lld m %d %-6s: stopped at %lld of %lld iterations, %zu-byte state, iterates and final state bitwise equal\n",
           k == ROSEN ? "rosenbrock" : "circle", (long long)n, m, hvp ? "HVP" : "L-BFGS", (long long)stop_k,
           (long long)full_iters, size_a);
    cs_free(buf_a);
    cs_free(buf_b);
    free(a.trace);
    free(b.trace);
}

static void optimizer_newton_cg_resume_is_exact(void **state)
{
    (void)state;
    resume_case(ROSEN, 100, 0, false, 7, 40);
    resume_case(ROSEN, 100, 0, true, 5, 30);
    resume_case(CIRCLE_IN, 2, 1, false, 4, 25);
    resume_case(CIRCLE_OUT, 2, 1, true, 3, 25);
}

/* The comparison of the backends on the problems above (iterations / evaluations). */
static void optimizer_comparison_table(void **state)
{
    (void)state;
    printf("    | problem | method | status | iterations | evaluations | failed | error |\n");
    printf("    |---|---|---|---:|---:|---:|---:|\n");
    for (int i = 0; i < nrows; ++i)
        printf("    | %s | %s | %s | %lld | %lld | %lld | %.1e |\n", rows[i].problem, rows[i].method,
               cs_opt_status_name(rows[i].status), (long long)rows[i].iterations, (long long)rows[i].evaluations,
               (long long)rows[i].failed, rows[i].error);
}

int test_optimizer_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(optimizer_rosenbrock),
        cmocka_unit_test(optimizer_ill_conditioned_quadratic),
        cmocka_unit_test(optimizer_circle_constraint),
        cmocka_unit_test(optimizer_bounds),
        cmocka_unit_test(optimizer_failed_evaluations_recover),
        cmocka_unit_test(optimizer_failed_start),
        cmocka_unit_test(optimizer_stop_rules),
        cmocka_unit_test(optimizer_xtol),
        cmocka_unit_test(optimizer_ipopt_ignores_option_file),
        cmocka_unit_test(optimizer_rejects_invalid_input),
        cmocka_unit_test(optimizer_newton_cg_resume_is_exact),
        cmocka_unit_test(optimizer_comparison_table),
    };
    return cmocka_run_group_tests_name("optimizer", tests, NULL, NULL);
}
