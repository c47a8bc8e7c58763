/* Tests of the sparse Newton minimizer on small chain models with tridiagonal Hessians. */
#include "test_util.h"
#include "fd_check.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/newton.h"

/* LAPACK dense Cholesky solve (reference solutions). */
void dposv_(const char *uplo, const int *n, const int *nrhs, double *a, const int *lda, double *b,
            const int *ldb, int *info);

#define NMAX 16
#define MAXREC 64

/* Context of every test model: E(x) = sum of chain terms on n variables. */
typedef struct chain {
    int64_t n;
    double b[NMAX];       /* linear term of the quadratic model */
    bool negate_gradient; /* inconsistent gradient (a model bug) */
    bool nan_away;        /* energy NaN everywhere but at x0 */
    double x0[NMAX];
    int accepts;          /* accept() calls */
    int retracts;         /* retract() calls */
    int fused;            /* gradient_hessian() calls */
    cs_status hessian_fails; /* returned by the Hessian when != CS_OK */
    double stiff;         /* K of the SOFT model (0: 1e8) */
    double offset;        /* constant added to the HYPER model's energy */
    int energy_calls;     /* energy() calls of the HYPER model */
    int naccepted;        /* accept() calls recorded by record_accept (at most MAXREC) */
    double xacc[MAXREC][NMAX]; /* the accepted points */
    int calls_at_accept[MAXREC]; /* energy_calls when each point was accepted */
} chain;

static cs_sparse *tridiagonal_pattern(void *ctx, cs_error *err)
{
    const chain *c = ctx;
    int64_t rows[NMAX], cols[NMAX];
    for (int64_t i = 0; i + 1 < c->n; ++i) rows[i] = i, cols[i] = i + 1;
    return cs_sparse_create(c->n, c->n - 1, rows, cols, err);
}

static cs_status count_accept(void *ctx, double *x, cs_error *err)
{
    (void)x, (void)err;
    ((chain *)ctx)->accepts += 1;
    return CS_OK;
}

/* Quadratic: E = 1/2 x^T A x - b^T x, A = tridiag(-1, 3, -1). */
static cs_status quad_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    double s = 0;
    for (int64_t i = 0; i < c->n; ++i) s += 1.5 * x[i] * x[i] - c->b[i] * x[i];
    for (int64_t i = 0; i + 1 < c->n; ++i) s -= x[i] * x[i + 1];
    *e = s;
    return CS_OK;
}

static cs_status quad_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) {
        g[i] = 3.0 * x[i] - c->b[i] - (i > 0 ? x[i - 1] : 0) - (i + 1 < c->n ? x[i + 1] : 0);
        if (c->negate_gradient) g[i] = -g[i];
    }
    return CS_OK;
}

static cs_status quad_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)x;
    const chain *c = ctx;
    if (c->hessian_fails != CS_OK) return cs_error_set(err, c->hessian_fails, "test: Hessian refused");
    for (int64_t i = 0; i < c->n; ++i) cs_sparse_add(h, i, i, 3.0);
    for (int64_t i = 0; i + 1 < c->n; ++i) cs_sparse_add(h, i, i + 1, -1.0);
    return CS_OK;
}

/* Extended Rosenbrock chain: E = sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2. */
static cs_status rosen_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    double s = 0;
    for (int64_t i = 0; i + 1 < c->n; ++i) {
        double r = x[i + 1] - x[i] * x[i];
        s += 100.0 * r * r + (1.0 - x[i]) * (1.0 - x[i]);
    }
    *e = s;
    return CS_OK;
}

static cs_status rosen_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    memset(g, 0, (size_t)c->n * sizeof *g);
    for (int64_t i = 0; i + 1 < c->n; ++i) {
        double r = x[i + 1] - x[i] * x[i];
        g[i] += -400.0 * x[i] * r - 2.0 * (1.0 - x[i]);
        g[i + 1] += 200.0 * r;
    }
    return CS_OK;
}

static cs_status rosen_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i + 1 < c->n; ++i) {
        double r = x[i + 1] - x[i] * x[i];
        int64_t idx[2] = {i, i + 1};
        double blk[4] = {800.0 * x[i] * x[i] - 400.0 * r + 2.0, -400.0 * x[i], -400.0 * x[i], 200.0};
        cs_sparse_add_block(h, 2, idx, blk);
    }
    return CS_OK;
}

/* Double well per variable: E = sum (x_i^2 - 1)^2, maximum at 0, minima at +-1. */
static cs_status well_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    double s = 0;
    for (int64_t i = 0; i < c->n; ++i) s += (x[i] * x[i] - 1) * (x[i] * x[i] - 1);
    *e = s;
    return CS_OK;
}

static cs_status well_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) g[i] = 4 * x[i] * (x[i] * x[i] - 1);
    return CS_OK;
}

static cs_status well_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) cs_sparse_add(h, i, i, 12 * x[i] * x[i] - 4);
    return CS_OK;
}

/* A stiff spring next to a soft double well: E = ½ K x0² + ε (x1⁴/4 − x1²/2), K = 1e8 (or
 * chain.stiff), ε = 1e-3. Near x1 = 0 the Hessian is indefinite with curvature −ε, while the shift
 * that makes it definite is scaled by the mean |diagonal| (K/2): the shifted steps in x1 are about
 * ε/τ ~ 1e-3 of Newton's for K = 1e8. */
enum { SOFT_EPS_INV = 1000 };
static double soft_k(const chain *c) { return c->stiff > 0 ? c->stiff : 1e8; }

static cs_status soft_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    *e = 0.5 * soft_k(ctx) * x[0] * x[0] + (x[1] * x[1] * x[1] * x[1] / 4 - x[1] * x[1] / 2) / SOFT_EPS_INV;
    return CS_OK;
}

static cs_status soft_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    g[0] = soft_k(ctx) * x[0], g[1] = (x[1] * x[1] * x[1] - x[1]) / SOFT_EPS_INV;
    return CS_OK;
}

static cs_status soft_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)err;
    cs_sparse_add(h, 0, 0, soft_k(ctx));
    cs_sparse_add(h, 1, 1, (3 * x[1] * x[1] - 1) / SOFT_EPS_INV);
    return CS_OK;
}

/* Barrier: E = sum x_i - log x_i (minimum at 1); NaN for x < 0, +Inf at 0. With nan_away,
 * NaN at every point but x0. */
static cs_status barrier_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    double s = 0;
    for (int64_t i = 0; i < c->n; ++i) s += x[i] - log(x[i]);
    *e = (c->nan_away && memcmp(x, c->x0, (size_t)c->n * sizeof *x) != 0) ? NAN : s;
    return CS_OK;
}

static cs_status barrier_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) g[i] = 1.0 - 1.0 / x[i];
    return CS_OK;
}

static cs_status barrier_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) cs_sparse_add(h, i, i, 1.0 / (x[i] * x[i]));
    return CS_OK;
}

/* Convex, with an overshooting Newton step: E = offset + Σ w_i sqrt(1 + x_i²), w_i = 1 + i/4.
 * From x the full step goes to -x³, so every |x_i| > 1 overshoots to a higher energy and the
 * line search must backtrack. Counts its energy calls. */
static double hyper_value(const chain *c, const double *x)
{
    double s = c->offset;
    for (int64_t i = 0; i < c->n; ++i) s += (1.0 + 0.25 * (double)i) * sqrt(1.0 + x[i] * x[i]);
    return s;
}

static cs_status hyper_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    chain *c = ctx;
    c->energy_calls++;
    *e = hyper_value(c, x);
    return CS_OK;
}

static cs_status hyper_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) g[i] = (1.0 + 0.25 * (double)i) * x[i] / sqrt(1.0 + x[i] * x[i]);
    return CS_OK;
}

static cs_status hyper_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)err;
    const chain *c = ctx;
    for (int64_t i = 0; i < c->n; ++i) cs_sparse_add(h, i, i, (1.0 + 0.25 * (double)i) * pow(1.0 + x[i] * x[i], -1.5));
    return CS_OK;
}

/* Records every accepted point and the energy calls made until then. */
static cs_status record_accept(void *ctx, double *x, cs_error *err)
{
    (void)err;
    chain *c = ctx;
    c->accepts += 1;
    if (c->naccepted < MAXREC) {
        memcpy(c->xacc[c->naccepted], x, (size_t)c->n * sizeof *x);
        c->calls_at_accept[c->naccepted++] = c->energy_calls;
    }
    return CS_OK;
}

typedef enum model_kind { QUAD, ROSEN, WELL, BARRIER, SOFT, HYPER } model_kind;

static cs_model make_model(chain *c, model_kind kind)
{
    cs_model m = {.ctx = c, .nvars = c->n, .hessian_pattern = tridiagonal_pattern,
                  .accept = count_accept};
    switch (kind) {
    case QUAD: m.energy = quad_energy, m.gradient = quad_gradient, m.hessian = quad_hessian; break;
    case ROSEN: m.energy = rosen_energy, m.gradient = rosen_gradient, m.hessian = rosen_hessian; break;
    case WELL: m.energy = well_energy, m.gradient = well_gradient, m.hessian = well_hessian; break;
    case SOFT: m.energy = soft_energy, m.gradient = soft_gradient, m.hessian = soft_hessian; break;
    case HYPER:
        m.energy = hyper_energy, m.gradient = hyper_gradient, m.hessian = hyper_hessian, m.accept = record_accept;
        break;
    case BARRIER:
        m.energy = barrier_energy, m.gradient = barrier_gradient, m.hessian = barrier_hessian;
        break;
    }
    return m;
}

static chain make_chain(int64_t n)
{
    chain c;
    memset(&c, 0, sizeof c);
    c.n = n;
    for (int64_t i = 0; i < n; ++i) c.b[i] = 1.0 + 0.25 * (double)i;
    return c;
}

/* One solve; asserts the solver was created, returns the status. */
static cs_status run(const cs_model *m, const bool *fixed, const cs_newton_def *def, double *x,
                     cs_newton_report *rep, cs_error *err)
{
    cs_newton *s = cs_newton_create(m, fixed, def, err);
    assert_non_null(s);
    cs_status st = cs_newton_solve(s, x, rep, err);
    cs_newton_destroy(&s);
    assert_null(s);
    return st;
}

/* Dense copy of the free block of h: out[a*k + b] = h(f[a], f[b]); returns k. */
static int dense_free_block(const cs_sparse *h, const bool *fixed, double *out, int64_t *f)
{
    int k = 0;
    for (int64_t i = 0; i < h->n; ++i)
        if (!fixed || !fixed[i]) f[k++] = i;
    for (int a = 0; a < k; ++a)
        for (int b = 0; b < k; ++b) out[a * k + b] = cs_sparse_get(h, f[a], f[b]);
    return k;
}

/* Reference for the quadratic with fixed values: A_ff x_f = b_f - A_fc x_c (dense). */
static void quad_reference(const chain *c, const bool *fixed, const double *x_start, double *ref)
{
    cs_sparse *h = tridiagonal_pattern((void *)c, NULL);
    quad_hessian((void *)c, x_start, h, NULL);
    double a[NMAX * NMAX], rhs[NMAX], full[NMAX];
    int64_t f[NMAX];
    int k = dense_free_block(h, fixed, a, f);
    double xc[NMAX];
    for (int64_t i = 0; i < c->n; ++i) xc[i] = (fixed && fixed[i]) ? x_start[i] : 0.0;
    cs_sparse_matvec(h, xc, full);
    for (int j = 0; j < k; ++j) rhs[j] = c->b[f[j]] - full[f[j]];
    int one = 1, info = 0;
    dposv_("U", &k, &one, a, &k, rhs, &k, &info);
    assert_int_equal(info, 0);
    memcpy(ref, x_start, (size_t)c->n * sizeof *ref);
    for (int j = 0; j < k; ++j) ref[f[j]] = rhs[j];
    cs_sparse_destroy(&h);
}

static void newton_quadratic_one_iteration(void **state)
{
    (void)state;
    chain c = make_chain(10);
    cs_model m = make_model(&c, QUAD);
    double x[NMAX] = {0}, ref[NMAX];
    quad_reference(&c, NULL, x, ref);
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_OK);
    assert_int_equal(rep.status, CS_OK);
    assert_int_equal(rep.iterations, 1);
    assert_int_equal(rep.shifted_iterations, 0);
    assert_true(rep.stable);
    assert_int_equal(c.accepts, 2); /* start + one accepted step */
    assert_true(rep.grad_norm <= 1e-10 * rep.grad_norm0);
    assert_int_equal(rep.factorizations, 2); /* one step + the final stability check */
    assert_true(rep.seconds_total >= rep.seconds_factor && rep.seconds_factor >= 0);
    CS_CHECK_REL("quadratic: Newton vs dense solution", cs_test_rel_err(x, ref, 10, 1e-300), 1e-14);
}

static void newton_fixed_variables_keep_values(void **state)
{
    (void)state;
    chain c = make_chain(10);
    cs_model m = make_model(&c, QUAD);
    bool fixed[NMAX] = {false};
    fixed[0] = fixed[4] = fixed[9] = true;
    double x[NMAX] = {0}, ref[NMAX];
    x[0] = 2.0, x[4] = -1.5, x[9] = 0.25;
    quad_reference(&c, fixed, x, ref);
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, fixed, NULL, x, &rep, &err), CS_OK);
    assert_true(x[0] == 2.0 && x[4] == -1.5 && x[9] == 0.25);
    assert_int_equal(rep.iterations, 1);
    CS_CHECK_REL("quadratic, 3 fixed: Newton vs dense", cs_test_rel_err(x, ref, 10, 1e-300), 1e-14);
}

static void newton_all_fixed_is_trivially_converged(void **state)
{
    (void)state;
    chain c = make_chain(4);
    cs_model m = make_model(&c, ROSEN);
    bool fixed[4] = {true, true, true, true};
    double x[4] = {0.5, 0.5, 0.5, 0.5};
    cs_error err;
    cs_newton *s = cs_newton_create(&m, fixed, NULL, &err);
    assert_non_null(s);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_int_equal(rep.iterations, 0);
    assert_true(rep.stable);
    assert_true(x[0] == 0.5 && x[3] == 0.5);
    double g[4];
    rosen_gradient(&c, x, g, NULL);
    assert_memory_equal(cs_newton_gradient(s), g, sizeof g); /* reactions on fixed variables */
    double b[4] = {1, 2, 3, 4}, y[4];
    assert_int_equal(cs_newton_solve_last(s, b, y, &err), CS_OK);
    assert_true(y[0] == 0 && y[1] == 0 && y[2] == 0 && y[3] == 0);
    cs_newton_destroy(&s);
}

/* Start where the Rosenbrock chain's Hessian is indefinite (x_i = 0, x_{i+1} = 1). */
static void rosen_start(double *x, int64_t n)
{
    for (int64_t i = 0; i < n; ++i) x[i] = (i % 2 == 0) ? 0.0 : 1.0;
}

static void newton_rosenbrock_shifts_and_converges(void **state)
{
    (void)state;
    chain c = make_chain(12);
    cs_model m = make_model(&c, ROSEN);
    double x[NMAX];
    rosen_start(x, c.n);
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_OK);
    printf("    rosenbrock n=12: %d iterations, %d shifted, %lld factorizations, E = %.3e\n",
           rep.iterations, rep.shifted_iterations, (long long)rep.factorizations, rep.energy);
    assert_true(rep.shifted_iterations > 0);
    assert_true(rep.stable);
    assert_true(rep.grad_norm <= 1e-10 * rep.grad_norm0);
    assert_int_equal(c.accepts, rep.iterations + 1);
    double ones[NMAX] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
    CS_CHECK_REL("rosenbrock chain: x vs global minimum", cs_test_rel_err(x, ones, 12, 1.0), 1e-8);
    /* the same with a diagonal shift scale M */
    double scale[NMAX];
    for (int i = 0; i < NMAX; ++i) scale[i] = 1.0 + 0.1 * i;
    m.shift_scale = scale;
    rosen_start(x, c.n);
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_OK);
    assert_true(rep.shifted_iterations > 0 && rep.stable);
    assert_true(rep.grad_norm <= 1e-10 * rep.grad_norm0);
}

/* The iteration callback: one call per accepted iteration, numbered 1, 2, ..., with the energy and
 * gradient norm the report ends with. */
typedef struct seen_iterations {
    int calls, last;
    double energy, grad_norm;
    bool in_order;
} seen_iterations;

static void on_iteration(void *ctx, int iteration, double energy, double grad_norm)
{
    seen_iterations *s = ctx;
    s->in_order = s->in_order && iteration == s->last + 1;
    ++s->calls, s->last = iteration, s->energy = energy, s->grad_norm = grad_norm;
}

static void newton_iteration_callback(void **state)
{
    (void)state;
    chain c = make_chain(12);
    cs_model m = make_model(&c, ROSEN);
    double x[NMAX];
    rosen_start(x, c.n);
    seen_iterations seen = {.in_order = true};
    cs_newton_def def = cs_newton_def_default();
    def.iteration = on_iteration, def.iteration_ctx = &seen;
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, &def, x, &rep, &err), CS_OK);
    printf("    %d calls for %d iterations\n", seen.calls, rep.iterations);
    assert_true(rep.iterations > 5);
    assert_int_equal(seen.calls, rep.iterations);
    assert_true(seen.in_order);
    assert_true(seen.energy == rep.energy && seen.grad_norm == rep.grad_norm);
}

/* The cancel hook: asked before every iteration; stopping at the 4th question leaves x at the
 * third accepted iterate (its energy below the start's), CS_NOT_CONVERGED, report.cancelled. */
static bool cancel_at_fourth(void *ctx)
{
    int *asked = ctx;
    return ++*asked >= 4;
}

static void newton_cancel_hook(void **state)
{
    (void)state;
    chain c = make_chain(12);
    cs_model m = make_model(&c, ROSEN);
    double x[NMAX], e0;
    rosen_start(x, c.n);
    rosen_energy(&c, x, &e0, NULL);
    int asked = 0;
    cs_newton_def def = cs_newton_def_default();
    def.cancel = cancel_at_fourth, def.cancel_ctx = &asked;
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, &def, x, &rep, &err), CS_NOT_CONVERGED);
    printf("    cancelled: %d questions, %d iterations, E %.6g (start %.6g): %s\n", asked, rep.iterations, rep.energy, e0,
           err.message);
    assert_true(rep.cancelled);
    assert_int_equal(asked, 4);
    assert_int_equal(rep.iterations, 3);
    assert_true(rep.energy < e0);
    assert_non_null(strstr(err.message, "cancelled"));
    /* without the hook the same start converges, report.cancelled false */
    rosen_start(x, c.n);
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_OK);
    assert_false(rep.cancelled);
    assert_true(rep.iterations > 3);
}

static void newton_iteration_limit_not_converged(void **state)
{
    (void)state;
    chain c = make_chain(6);
    cs_model m = make_model(&c, ROSEN);
    cs_newton_def def = cs_newton_def_default();
    def.max_iter = 1;
    double x[NMAX];
    rosen_start(x, c.n);
    double e0;
    rosen_energy(&c, x, &e0, NULL);
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, &def, x, &rep, &err), CS_NOT_CONVERGED);
    assert_int_equal(err.status, CS_NOT_CONVERGED);
    assert_int_equal(rep.iterations, 1);
    assert_true(rep.energy < e0);
}

/* A retraction that halves the trial step's change of x[0] and fails on every third call (then
 * the straight point is used). */
static cs_status halving_retract(void *ctx, const double *x, double *xt, cs_error *err)
{
    chain *c = ctx;
    if (++c->retracts % 3 == 0) return cs_error_set(err, CS_ERR_NUMERIC, "retract: test failure");
    xt[0] = x[0] + 0.5 * (xt[0] - x[0]);
    return CS_OK;
}

/* The model's retraction shapes the line search's trial points: the solve still converges (the
 * retracted path is a descent path here), the callback runs, its failures fall back to the
 * straight point, and fixed variables keep their values. */
static void newton_retraction_hook(void **state)
{
    (void)state;
    chain c = make_chain(6);
    cs_model m = make_model(&c, ROSEN);
    m.retract = halving_retract;
    bool fixed[NMAX] = {false};
    fixed[3] = true;
    double x[NMAX];
    rosen_start(x, c.n);
    double x3 = x[3];
    cs_newton_report rep;
    cs_error err;
    cs_newton_def def = cs_newton_def_default();
    def.max_iter = 400;
    assert_int_equal(run(&m, fixed, &def, x, &rep, &err), CS_OK);
    printf("    %d iterations, %d retractions, |g| %.2e\n", rep.iterations, c.retracts, rep.grad_norm);
    assert_true(c.retracts >= rep.iterations && rep.iterations > 0);
    assert_true(x[3] == x3);
}

/* Rosenbrock's gradient and Hessian in one call (counted). */
static cs_status rosen_gradient_hessian(void *ctx, const double *x, double *g, cs_sparse *h, cs_error *err)
{
    ((chain *)ctx)->fused++;
    cs_status st = rosen_gradient(ctx, x, g, err);
    return st == CS_OK ? rosen_hessian(ctx, x, h, err) : st;
}

static cs_status unexpected_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)ctx, (void)x, (void)g, (void)err;
    fail_msg("model.gradient called although model.gradient_hessian is set");
    return CS_ERR_INVALID;
}

static cs_status unexpected_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)ctx, (void)x, (void)h, (void)err;
    fail_msg("model.hessian called although model.gradient_hessian is set");
    return CS_ERR_INVALID;
}

/* A model's gradient_hessian replaces the separate gradient and Hessian calls at the initial
 * and every accepted point: one call per point, the same iterates bit for bit, and the last
 * Hessian (kept for cs_newton_solve_last) is the one at the final point. */
static void newton_gradient_hessian_hook(void **state)
{
    (void)state;
    double x[2][NMAX];
    cs_newton_report rep[2];
    chain c[2] = {make_chain(6), make_chain(6)};
    for (int k = 0; k < 2; ++k) {
        cs_model m = make_model(&c[k], ROSEN);
        if (k == 1)
            m.gradient = unexpected_gradient, m.hessian = unexpected_hessian, m.gradient_hessian = rosen_gradient_hessian;
        rosen_start(x[k], c[k].n);
        cs_newton_def def = cs_newton_def_default();
        def.max_iter = 400;
        cs_error err;
        assert_int_equal(run(&m, NULL, &def, x[k], &rep[k], &err), CS_OK);
    }
    printf("    separate: %d iterations; fused: %d iterations, %d gradient_hessian calls\n", rep[0].iterations,
           rep[1].iterations, c[1].fused);
    assert_int_equal(rep[0].iterations, rep[1].iterations);
    assert_int_equal(c[1].fused, rep[1].iterations + 1);
    assert_memory_equal(x[0], x[1], sizeof(double) * (size_t)c[0].n);
    assert_true(rep[0].energy == rep[1].energy && rep[0].stable == rep[1].stable);
}

/* The same solver, first with a loose tolerance, then tightened with cs_newton_set_stopping,
 * continues to the tighter tolerance; invalid stopping rules are refused and change nothing. */
static void newton_set_stopping_tightens_later_solves(void **state)
{
    (void)state;
    chain c = make_chain(6);
    cs_model m = make_model(&c, ROSEN);
    cs_newton_def def = cs_newton_def_default();
    def.gtol_rel = 1e-2, def.gtol_abs = 0.0, def.energy_tol = 0.0, def.step_tol = 0.0;
    double x[NMAX];
    rosen_start(x, c.n);
    cs_error err;
    cs_newton *s = cs_newton_create(&m, NULL, &def, &err);
    assert_non_null(s);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    double loose = rep.grad_norm;
    assert_true(loose <= 1e-2 * rep.grad_norm0 && loose > 1e-10);
    assert_int_equal(cs_newton_set_stopping(s, -1, 0.0, 1e-10, &err), CS_ERR_INVALID);
    assert_int_equal(cs_newton_set_stopping(s, 100, 0.0, NAN, &err), CS_ERR_INVALID);
    assert_int_equal(cs_newton_set_stopping(s, 100, 0.0, 1e-10, &err), CS_OK);
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_true(rep.iterations >= 1);
    assert_true(rep.grad_norm <= 1e-10);
    cs_newton_destroy(&s);
}

/* stop_on_indefinite: the Rosenbrock chain from its indefinite start stops at once (x untouched,
 * the Hessian there available), and after cs_newton_set_def turns it off the same solver
 * converges; a start where the Hessian is definite is not affected. */
static void newton_stop_on_indefinite(void **state)
{
    (void)state;
    chain c = make_chain(8);
    cs_model m = make_model(&c, ROSEN);
    cs_newton_def def = cs_newton_def_default();
    def.stop_on_indefinite = true;
    double x[NMAX], x0[NMAX];
    rosen_start(x, c.n);
    memcpy(x0, x, sizeof x);
    cs_error err;
    cs_newton *s = cs_newton_create(&m, NULL, &def, &err);
    assert_non_null(s);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_NOT_POSDEF);
    printf("    stopped: %s (iterations %d, indefinite_stop %d, stable %d)\n", err.message, rep.iterations,
           rep.indefinite_stop, rep.stable);
    assert_true(rep.indefinite_stop && !rep.stable && rep.iterations == 0);
    assert_memory_equal(x, x0, sizeof(double) * (size_t)c.n);
    double h01 = cs_sparse_get(cs_newton_hessian(s), 0, 0);
    assert_true(h01 != 0.0); /* the Hessian at the stop is there */
    assert_true(cs_newton_get_def(s).stop_on_indefinite);
    def.stop_on_indefinite = false;
    def.armijo_c1 = 2.0;
    assert_int_equal(cs_newton_set_def(s, &def, &err), CS_ERR_INVALID);
    def.armijo_c1 = 1e-4;
    assert_int_equal(cs_newton_set_def(s, &def, &err), CS_OK);
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_true(!rep.indefinite_stop && rep.stable && rep.shifted_iterations > 0);
    /* from near the minimum (definite all the way) the stop never triggers */
    def.stop_on_indefinite = true;
    assert_int_equal(cs_newton_set_def(s, &def, &err), CS_OK);
    for (int64_t i = 0; i < c.n; ++i) x[i] = 1.0 + 0.01 * (double)(i % 3);
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_true(!rep.indefinite_stop && rep.stable && rep.shifted_iterations == 0);
    cs_newton_destroy(&s);
}

static void newton_saddle_start_converged_but_unstable(void **state)
{
    (void)state;
    chain c = make_chain(5);
    cs_model m = make_model(&c, WELL);
    double x[NMAX] = {0.0, 1.0, -1.0, 0.0, 1.0}; /* gradient exactly zero, two maxima directions */
    cs_error err;
    cs_newton *s = cs_newton_create(&m, NULL, NULL, &err);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_int_equal(rep.iterations, 0);
    assert_false(rep.stable);
    double b[NMAX] = {1, 1, 1, 1, 1}, y[NMAX];
    assert_int_equal(cs_newton_solve_last(s, b, y, &err), CS_NOT_POSDEF);
    /* from a perturbed start it leaves the maxima for minima */
    x[0] = 1e-3, x[3] = -0.2;
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_true(rep.stable && rep.shifted_iterations > 0);
    for (int i = 0; i < 5; ++i) assert_true(fabs(fabs(x[i]) - 1.0) < 1e-10);
    cs_newton_destroy(&s);
}

/* Leaving a soft saddle: the shifted Newton steps crawl (about 1e-3 of the distance per step),
 * the extrapolating line search doubles them while the energy falls. */
static void newton_expansion_leaves_soft_saddle(void **state)
{
    (void)state;
    chain c = make_chain(2);
    cs_model m = make_model(&c, SOFT);
    cs_newton_def d = cs_newton_def_default();
    d.max_iter = 300;
    cs_newton_report rep;
    cs_error err;
    double x[2] = {0.0, 1e-2};
    assert_int_equal(run(&m, NULL, &d, x, &rep, &err), CS_OK);
    assert_true(rep.stable);
    assert_true(fabs(x[0]) < 1e-12 && fabs(x[1] - 1.0) < 1e-8);
    int with = rep.iterations;
    d.max_expansions = 0;
    x[0] = 0.0, x[1] = 1e-2;
    cs_status st = run(&m, NULL, &d, x, &rep, &err);
    print_message("    soft saddle: %d iterations with expansion, %s after %d without (x1 = %.3g)\n", with,
                  cs_status_name(st), rep.iterations, x[1]);
    assert_true(with <= 40);
    assert_true(st == CS_NOT_CONVERGED || rep.iterations > 5 * with);
}

/* SOFT with a stiffness K chosen so that the first shift that makes the Hessian definite, τ =
 * shift_initial 4^6 (K + h)/2, is 1.01 h, with h = ε (1 − 3 x1²) the soft well's negative
 * curvature at x1 = 0.05: the shifted step in x1 is then 100 x1 (a snap-through's overshoot in
 * miniature) and fails at full length, while the stiff x0 needs its full Newton correction. A
 * damped step (a larger shift) shortens only x1 and solves x0 at once; backtracking shortens both
 * and leaves most of x0. */
static void newton_damping_keeps_the_stiff_correction(void **state)
{
    (void)state;
    const double x1 = 0.05, h = (1.0 - 3.0 * x1 * x1) / SOFT_EPS_INV;
    chain c = make_chain(2);
    c.stiff = 2.0 * 1.01 * h / (1e-8 * 4096.0) - h;
    cs_model m = make_model(&c, SOFT);
    cs_newton_def d = cs_newton_def_default();
    d.max_iter = 1;
    cs_newton_report rep;
    cs_error err;
    double left[2];
    for (int k = 0; k < 2; ++k) {
        d.max_dampings = k == 0 ? 8 : 0;
        double x[2] = {1e-2, x1};
        cs_status st = run(&m, NULL, &d, x, &rep, &err);
        assert_true(st == CS_NOT_CONVERGED && rep.iterations == 1 && rep.shifted_iterations == 1);
        left[k] = x[0] / 1e-2;
    }
    print_message("    one shifted step: stiff residual %.2e of the start damped, %.2e backtracked\n", left[0], left[1]);
    assert_true(fabs(left[0]) < 1e-3);
    assert_true(fabs(left[1]) > 0.5);
    /* and the solve still ends at the minimum x = (0, 1) */
    d = cs_newton_def_default(), d.max_dampings = 8;
    double x[2] = {1e-2, x1};
    assert_int_equal(run(&m, NULL, &d, x, &rep, &err), CS_OK);
    assert_true(rep.stable && fabs(x[0]) < 1e-12 && fabs(x[1] - 1.0) < 1e-8);
}

/* With K = 1e10 the shift damps x1 by about 5e4, more than the line search's 2^10 lengthening:
 * lowering the start of the shift search after such steps (shift_floor_min) cuts the crawl. */
static void newton_shift_floor_adapts_to_overdamping(void **state)
{
    (void)state;
    chain c = make_chain(2);
    c.stiff = 1e10;
    cs_model m = make_model(&c, SOFT);
    cs_newton_def d = cs_newton_def_default();
    d.max_iter = 300;
    cs_newton_report rep;
    cs_error err;
    int its[2];
    for (int k = 0; k < 2; ++k) {
        d.shift_floor_min = k == 0 ? 1e-2 : 1.0;
        double x[2] = {0.0, 1e-2};
        assert_int_equal(run(&m, NULL, &d, x, &rep, &err), CS_OK);
        assert_true(rep.stable && fabs(x[1] - 1.0) < 1e-8);
        its[k] = rep.iterations;
    }
    print_message("    over-damped shifts: %d iterations with the adaptive floor, %d without\n", its[0], its[1]);
    assert_true(its[0] < its[1]);
}

static void newton_nan_energy_in_line_search(void **state)
{
    (void)state;
    chain c = make_chain(3);
    cs_model m = make_model(&c, BARRIER);
    double x[NMAX] = {3.0, 0.5, 5.0}; /* full Newton steps leave the domain x > 0 */
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_OK);
    for (int i = 0; i < 3; ++i) assert_true(fabs(x[i] - 1.0) < 1e-9);
    /* NaN everywhere but at the start: a stall, with the start point kept */
    c.nan_away = true;
    double x0[3] = {3.0, 0.5, 5.0};
    memcpy(c.x0, x0, sizeof x0);
    memcpy(x, x0, sizeof x0);
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_STALLED);
    assert_int_equal(err.status, CS_STALLED);
    assert_non_null(strstr(err.message, "halvings"));
    assert_memory_equal(x, x0, sizeof x0);
    assert_true(rep.stable); /* the barrier's Hessian is positive definite at x0 */
}

/* Huge but finite gradients: their sum of squares overflows, which once made the norm infinite
 * and passed the relative stopping test at once ("converged after 0 iterations"). */
static void newton_huge_gradient_never_converges(void **state)
{
    (void)state;
    chain c = make_chain(4);
    double sum = 0;
    for (int i = 0; i < 4; ++i) c.b[i] = 1e200 * (1.0 + 0.25 * i), sum += (1.0 + 0.25 * i) * (1.0 + 0.25 * i);
    cs_model m = make_model(&c, QUAD);
    double x[NMAX] = {0};
    cs_newton_report rep;
    cs_error err;
    cs_status st = run(&m, NULL, NULL, x, &rep, &err);
    /* the minimum, -b^T A^-1 b / 2 ~ -1e400, is not representable: never CS_OK */
    assert_int_not_equal(st, CS_OK);
    assert_int_equal(rep.status, st);
    CS_CHECK_REL("|g(0)| of entries ~1e200 (scaled norm)", fabs(rep.grad_norm0 - 1e200 * sqrt(sum)) / (1e200 * sqrt(sum)),
                 1e-15);
    /* a gradient whose norm exceeds the double range is an error at the start */
    for (int i = 0; i < 4; ++i) c.b[i] = 1.5e308;
    memset(x, 0, sizeof x);
    cs_error_clear(&err);
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_ERR_NUMERIC);
    assert_int_equal(rep.status, CS_ERR_NUMERIC);
    assert_non_null(strstr(err.message, "gradient norm overflows"));
}

/* Line-search invariants along a whole solve of the overshooting model: the accepted energies
 * never rise, and every accepted step x_k → x_{k+1} is an Armijo decrease with the def's c1,
 * E_{k+1} <= E_k + c1 g_k·(x_{k+1} − x_k) (the step is α d: no retraction), up to the solver's
 * round-off slack of 1e-14 max(1, |E_k|) (N&W eq. 3.4). Energies near 0 and far from it (an
 * offset, as a load potential gives: a slack relative to |E| must stay at round-off), c1 as
 * default and large (0.3: a sign error in the test would accept rises up to c1 |g·d|), from a
 * far start and from one whose full step overshoots only slightly (E rises by 0.77). */
static void newton_accepted_steps_decrease_energy(void **state)
{
    (void)state;
    const double offsets[2] = {0.0, 1000.0}, c1s[2] = {1e-4, 0.3};
    const double starts[2][3] = {{2.0, -1.6, 1.3}, {1.2, -1.1, 1.05}};
    int steps = 0;
    double tightest = INFINITY;
    for (int o = 0; o < 2; ++o)
        for (int k = 0; k < 4; ++k) {
            chain c = make_chain(3);
            c.offset = offsets[o];
            cs_model m = make_model(&c, HYPER);
            cs_newton_def def = cs_newton_def_default();
            def.armijo_c1 = c1s[k % 2];
            double x[NMAX] = {starts[k / 2][0], starts[k / 2][1], starts[k / 2][2]};
            cs_newton_report rep;
            cs_error err;
            assert_int_equal(run(&m, NULL, &def, x, &rep, &err), CS_OK);
            assert_int_equal(c.naccepted, rep.iterations + 1);
            assert_true(rep.iterations >= 3);
            for (int a = 0; a + 1 < c.naccepted; ++a) {
                const double *x0 = c.xacc[a], *x1 = c.xacc[a + 1];
                double g[NMAX], slope = 0;
                hyper_gradient(&c, x0, g, NULL);
                for (int64_t i = 0; i < c.n; ++i) slope += g[i] * (x1[i] - x0[i]);
                double e0 = hyper_value(&c, x0), e1 = hyper_value(&c, x1), slack = 1e-14 * fmax(1.0, fabs(e0));
                if (!(e1 <= e0 + slack))
                    fail_msg("offset %g, c1 %g, step %d: energy rose from %.17g to %.17g", c.offset, def.armijo_c1, a,
                             e0, e1);
                if (!(slope < 0 && e1 <= e0 + def.armijo_c1 * slope + slack))
                    fail_msg("offset %g, c1 %g, step %d: not an Armijo decrease (E %.17g -> %.17g, c1 g.dx %.3e)",
                             c.offset, def.armijo_c1, a, e0, e1, def.armijo_c1 * slope);
                if (slope < -1e-8) tightest = fmin(tightest, (e0 - e1) / (-def.armijo_c1 * slope));
                ++steps;
            }
            assert_true(rep.energy == hyper_value(&c, x));
        }
    printf("    %d accepted steps: energy never rose, Armijo held at each; smallest decrease / (c1 |g.dx|) %.3f\n", steps,
           tightest);
}

/* From x = 2 the full Newton step of the overshooting model lands at -8 (E from √5 to √65), half
 * of it at -3 (√10, still above), a quarter at -0.5: the first iteration evaluates exactly three
 * trial energies (two backtracks) and accepts x = 2 − ¼ (2 + 2³) = −0.5. */
static void newton_overshoot_backtracks(void **state)
{
    (void)state;
    chain c = make_chain(1);
    cs_model m = make_model(&c, HYPER);
    double x[NMAX] = {2.0};
    cs_newton_report rep;
    cs_error err;
    assert_int_equal(run(&m, NULL, NULL, x, &rep, &err), CS_OK);
    assert_true(c.naccepted >= 2);
    int trials = c.calls_at_accept[1] - c.calls_at_accept[0] - 1; /* minus the initial energy */
    printf("    first iteration: %d trial energies, accepted x = %.17g; %d iterations to |x| = %.1e\n", trials,
           c.xacc[1][0], rep.iterations, fabs(x[0]));
    assert_int_equal(c.calls_at_accept[0], 0);
    assert_int_equal(trials, 3);
    assert_true(c.xacc[1][0] == -0.5);
    assert_true(fabs(x[0]) < 1e-9);
}

/* The test models' own derivatives against central differences (tests/fd_check.h), at a point
 * away from their minima: columns and random directions, all variables and a mask of four. */
static void newton_test_models_derivatives(void **state)
{
    (void)state;
    const model_kind kinds[5] = {QUAD, ROSEN, WELL, BARRIER, HYPER};
    const char *names[5] = {"quadratic", "rosenbrock", "double well", "barrier", "overshooting"};
    for (int k = 0; k < 5; ++k) {
        chain c = make_chain(6);
        cs_model m = make_model(&c, kinds[k]);
        m.accept = NULL; /* the counters keep no chart */
        double x[NMAX] = {0.7, 1.3, 0.4, 2.1, 0.9, 1.6};
        const bool mask[NMAX] = {true, false, true, true, false, true};
        cs_test_fd_def d = cs_test_fd_def_default();
        for (int v = 0; v < 4; ++v) {
            d.ndirections = v % 2 ? 4 : 0, d.mask = v < 2 ? NULL : mask;
            cs_test_fd_report r = cs_test_fd_check(&m, x, &d);
            assert_int_equal(r.ndirections, v % 2 ? 4 : (v < 2 ? 6 : 4));
            cs_test_fd_expect(names[k], &r, &d);
        }
    }
}

/* Solve the quadratic model of c from x = 0 and check the status in result and report. */
static void expect_quad_status(chain *c, cs_status want, cs_error *err)
{
    cs_model m = make_model(c, QUAD);
    double x[NMAX] = {0};
    cs_newton_report rep;
    assert_int_equal(run(&m, NULL, NULL, x, &rep, err), want);
    assert_int_equal(rep.status, want);
    assert_int_equal(err->status, want);
    assert_int_equal(rep.iterations, 0);
}

static void newton_wrong_gradient_stalls(void **state)
{
    (void)state;
    chain c = make_chain(8);
    c.negate_gradient = true; /* Newton "descent" direction is an ascent direction of E */
    cs_error err;
    expect_quad_status(&c, CS_STALLED, &err);
}

static void newton_callback_error_propagates(void **state)
{
    (void)state;
    chain c = make_chain(4);
    c.hessian_fails = CS_ERR_NUMERIC;
    cs_error err;
    expect_quad_status(&c, CS_ERR_NUMERIC, &err);
    assert_string_equal(err.message, "test: Hessian refused");
}

/* Create with one def field changed must fail naming the field. */
static void expect_bad_def(const cs_model *m, cs_newton_def def, const char *field)
{
    cs_error err;
    assert_null(cs_newton_create(m, NULL, &def, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    if (!strstr(err.message, field)) fail_msg("message '%s' does not name %s", err.message, field);
}

static void newton_rejects_invalid_input(void **state)
{
    (void)state;
    chain c = make_chain(4);
    cs_model m = make_model(&c, QUAD);
    cs_newton_def d0 = cs_newton_def_default(), d;
    d = d0, d.max_iter = -1, expect_bad_def(&m, d, "max_iter");
    d = d0, d.gtol_rel = NAN, expect_bad_def(&m, d, "gtol_rel");
    d = d0, d.gtol_abs = -1e-3, expect_bad_def(&m, d, "gtol_abs");
    d = d0, d.armijo_c1 = 0.0, expect_bad_def(&m, d, "armijo_c1");
    d = d0, d.armijo_c1 = 1.5, expect_bad_def(&m, d, "armijo_c1");
    d = d0, d.max_backtracks = -2, expect_bad_def(&m, d, "max_backtracks");
    d = d0, d.max_expansions = -1, expect_bad_def(&m, d, "max_expansions");
    d = d0, d.max_expansions = 61, expect_bad_def(&m, d, "max_expansions");
    d = d0, d.max_dampings = -1, expect_bad_def(&m, d, "max_dampings");
    d = d0, d.max_dampings = 61, expect_bad_def(&m, d, "max_dampings");
    d = d0, d.damping_growth = 1.0, expect_bad_def(&m, d, "damping_growth");
    d = d0, d.damping_growth = NAN, expect_bad_def(&m, d, "damping_growth");
    d = d0, d.shift_initial = 0.0, expect_bad_def(&m, d, "shift_initial");
    d = d0, d.shift_initial = INFINITY, expect_bad_def(&m, d, "shift_initial");
    d = d0, d.shift_growth = 1.0, expect_bad_def(&m, d, "shift_growth");
    d = d0, d.max_shifts = 0, expect_bad_def(&m, d, "max_shifts");
    d = d0, d.shift_floor_min = 0.0, expect_bad_def(&m, d, "shift_floor_min");
    d = d0, d.shift_floor_min = 1.5, expect_bad_def(&m, d, "shift_floor_min");
    cs_model bad = m;
    bad.energy = NULL, expect_bad_def(&bad, d0, "energy");
    bad = m, bad.nvars = 0, expect_bad_def(&bad, d0, "nvars");
    bad = m, bad.nvars = 3, expect_bad_def(&bad, d0, "pattern"); /* 4 x 4 pattern */
    double scale[4] = {1, 1, -1, 1};
    bad = m, bad.shift_scale = scale, expect_bad_def(&bad, d0, "shift_scale");
    cs_error err;
    cs_newton *s = cs_newton_create(&m, NULL, NULL, &err);
    double x[4] = {0, NAN, 0, 0}, b[4] = {0}, y[4];
    assert_int_equal(cs_newton_solve(s, x, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_newton_solve_last(s, b, y, &err), CS_ERR_INVALID); /* before a solve */
    cs_newton_destroy(&s);
}

static void newton_solve_last_matches_dense(void **state)
{
    (void)state;
    chain c = make_chain(9);
    cs_model m = make_model(&c, ROSEN);
    bool fixed[NMAX] = {false};
    fixed[2] = fixed[7] = true;
    double x[NMAX];
    rosen_start(x, c.n);
    x[2] = x[7] = 1.0;
    cs_error err;
    cs_newton *s = cs_newton_create(&m, fixed, NULL, &err);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, x, &rep, &err), CS_OK);
    assert_true(rep.stable);
    double a[NMAX * NMAX], b[NMAX], y[NMAX], ref[NMAX], yf[NMAX];
    int64_t f[NMAX];
    int k = dense_free_block(cs_newton_hessian(s), fixed, a, f);
    for (int i = 0; i < 9; ++i) b[i] = cos(1.0 + i);
    for (int j = 0; j < k; ++j) ref[j] = b[f[j]];
    int one = 1, info = 0;
    dposv_("U", &k, &one, a, &k, ref, &k, &info);
    assert_int_equal(info, 0);
    assert_int_equal(cs_newton_solve_last(s, b, y, &err), CS_OK);
    assert_true(y[2] == 0.0 && y[7] == 0.0);
    for (int j = 0; j < k; ++j) yf[j] = y[f[j]];
    CS_CHECK_REL("solve_last vs dense solve of H_ff", cs_test_rel_err(yf, ref, (size_t)k, 1e-300), 1e-12);
    cs_newton_destroy(&s);
}

int test_newton_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(newton_quadratic_one_iteration),
        cmocka_unit_test(newton_fixed_variables_keep_values),
        cmocka_unit_test(newton_all_fixed_is_trivially_converged),
        cmocka_unit_test(newton_rosenbrock_shifts_and_converges),
        cmocka_unit_test(newton_iteration_callback),
        cmocka_unit_test(newton_cancel_hook),
        cmocka_unit_test(newton_iteration_limit_not_converged),
        cmocka_unit_test(newton_set_stopping_tightens_later_solves),
        cmocka_unit_test(newton_retraction_hook),
        cmocka_unit_test(newton_gradient_hessian_hook),
        cmocka_unit_test(newton_stop_on_indefinite),
        cmocka_unit_test(newton_saddle_start_converged_but_unstable),
        cmocka_unit_test(newton_expansion_leaves_soft_saddle),
        cmocka_unit_test(newton_shift_floor_adapts_to_overdamping),
        cmocka_unit_test(newton_damping_keeps_the_stiff_correction),
        cmocka_unit_test(newton_nan_energy_in_line_search),
        cmocka_unit_test(newton_huge_gradient_never_converges),
        cmocka_unit_test(newton_accepted_steps_decrease_energy),
        cmocka_unit_test(newton_overshoot_backtracks),
        cmocka_unit_test(newton_test_models_derivatives),
        cmocka_unit_test(newton_wrong_gradient_stalls),
        cmocka_unit_test(newton_callback_error_propagates),
        cmocka_unit_test(newton_rejects_invalid_input),
        cmocka_unit_test(newton_solve_last_matches_dense),
    };
    return cmocka_run_group_tests_name("newton", tests, NULL, NULL);
}
