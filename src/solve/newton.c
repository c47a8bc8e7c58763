/* Sparse Newton minimizer with Hessian shift and Armijo line search
 * (see include/cshell/newton.h; Nocedal & Wright, Numerical Optimization, 2nd ed.,
 * §3.1 (Armijo condition, eq. 3.4) and §3.4 (Hessian modification, Algorithm 3.3)).
 *
 * Fixed variables are eliminated once: the reduced Hessian H_ff is a submatrix of
 * the full one with a value map, so each iteration only copies values and redoes
 * the numeric Cholesky factorization on a pattern analyzed at creation. All
 * vectors are allocated at creation; the loop itself does not allocate. */
#include "cshell/newton.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct cs_newton {
    cs_model model;
    cs_newton_def def;
    int64_t n, nfree;
    int64_t *free_idx; /* nfree indices of the free variables, increasing */
    int64_t *fixed_idx; /* n - nfree indices of the fixed variables, increasing */
    cs_sparse *h;      /* full Hessian (pattern from the model) */
    cs_sparse *hf;     /* reduced Hessian H_ff; NULL when every variable is fixed */
    int64_t *map;      /* hf->values[k] = h->values[map[k]] */
    int64_t *diag;     /* nfree positions of the diagonal of hf in hf->values */
    double *scale;     /* nfree shift scale M_ff; NULL = identity */
    double scale_mean; /* mean of M_ff (1 for identity) */
    cs_cholesky *chol;
    double *g;  /* n: gradient at the current point */
    double *xt; /* n: line-search trial point */
    double *d;  /* nfree: direction; also solve workspace */
    double *v, *w; /* nfree: negative-curvature direction and a matrix-vector product */
    /* per-solve state */
    double tau_last; /* last successful shift of this solve (0 = none yet) */
    double shift_floor; /* start of the shift search, relative to shift_initial (adapt_floor) */
    bool h_at_x;     /* h and hf hold the Hessian at the current point */
    int unshifted;   /* at the current point: -1 not tried, 0 indefinite, 1 chol holds L L^T = H_ff */
    bool solved;     /* a solve has reached its final point */
};

cs_newton_def cs_newton_def_default(void)
{
    return (cs_newton_def){.max_iter = 100,
                           .gtol_rel = 1e-10,
                           .gtol_abs = 1e-12,
                           .energy_tol = 1e-14,
                           .step_tol = 1e-13,
                           .negative_curvature = true,
                           .escape_hint = NULL,
                           .stop_on_indefinite = false,
                           .armijo_c1 = 1e-4,
                           .max_backtracks = 40,
                           .max_expansions = 10,
                           .max_dampings = 0,
                           .damping_growth = 2.0,
                           .shift_initial = 1e-8,
                           .shift_growth = 4.0,
                           .shift_floor_min = 1e-2,
                           .max_shifts = 60,
                           .verbose = false,
                           .iteration = NULL,
                           .iteration_ctx = NULL,
                           .cancel = NULL,
                           .cancel_ctx = NULL};
}

/* ---- validation ------------------------------------------------------------------- */

#define CS_NEED(cond, field, rule)                                                             \
    do {                                                                                       \
        if (!(cond))                                                                           \
            return cs_error_set(err, CS_ERR_INVALID, "newton: def.%s = %g must be %s", #field, \
                                (double)def->field, rule);                                     \
    } while (0)

static cs_status check_def(const cs_newton_def *def, cs_error *err)
{
    /* NaN fails every comparison, so the range tests also reject it */
    CS_NEED(def->max_iter >= 0, max_iter, ">= 0");
    CS_NEED(isfinite(def->gtol_rel) && def->gtol_rel >= 0, gtol_rel, "finite and >= 0");
    CS_NEED(isfinite(def->gtol_abs) && def->gtol_abs >= 0, gtol_abs, "finite and >= 0");
    CS_NEED(isfinite(def->energy_tol) && def->energy_tol >= 0, energy_tol, "finite and >= 0");
    CS_NEED(isfinite(def->step_tol) && def->step_tol >= 0, step_tol, "finite and >= 0");
    CS_NEED(def->armijo_c1 > 0 && def->armijo_c1 < 1, armijo_c1, "in (0, 1)");
    CS_NEED(def->max_backtracks >= 0, max_backtracks, ">= 0");
    CS_NEED(def->max_expansions >= 0 && def->max_expansions <= 60, max_expansions, "in [0, 60]");
    CS_NEED(def->max_dampings >= 0 && def->max_dampings <= 60, max_dampings, "in [0, 60]");
    CS_NEED(def->damping_growth > 1.0 && def->damping_growth <= 1e3, damping_growth, "in (1, 1000]");
    CS_NEED(isfinite(def->shift_initial) && def->shift_initial > 0, shift_initial, "finite and > 0");
    CS_NEED(isfinite(def->shift_growth) && def->shift_growth > 1, shift_growth, "finite and > 1");
    CS_NEED(def->shift_floor_min > 0 && def->shift_floor_min <= 1, shift_floor_min, "in (0, 1]");
    CS_NEED(def->max_shifts >= 1, max_shifts, ">= 1");
    return CS_OK;
}
#undef CS_NEED

static cs_status check_model(const cs_model *m, cs_error *err)
{
    if (!m) return cs_error_set(err, CS_ERR_INVALID, "newton: model is NULL");
    const char *missing = !m->energy            ? "energy"
                          : !m->gradient        ? "gradient"
                          : !m->hessian         ? "hessian"
                          : !m->hessian_pattern ? "hessian_pattern"
                                                : NULL;
    if (missing) return cs_error_set(err, CS_ERR_INVALID, "newton: model.%s callback is NULL", missing);
    if (m->nvars <= 0)
        return cs_error_set(err, CS_ERR_INVALID, "newton: model.nvars = %lld must be > 0",
                            (long long)m->nvars);
    return CS_OK;
}

/* ---- creation ---------------------------------------------------------------------- */

void cs_newton_destroy(cs_newton **s)
{
    if (!s || !*s) return;
    cs_newton *p = *s;
    cs_free(p->free_idx);
    cs_free(p->fixed_idx);
    cs_sparse_destroy(&p->h);
    cs_sparse_destroy(&p->hf);
    cs_free(p->map);
    cs_free(p->diag);
    cs_free(p->scale);
    cs_cholesky_destroy(&p->chol);
    cs_free(p->g);
    cs_free(p->xt);
    cs_free(p->d);
    cs_free(p->v);
    cs_free(p->w);
    cs_free(p);
    *s = NULL;
}

/* Vectors of the solver; sizes are at least 1 so that cs_malloc(0) is never taken for failure. */
static cs_status alloc_vectors(cs_newton *s, const bool *fixed, cs_error *err)
{
    size_t n = (size_t)s->n, nf = (size_t)(s->nfree > 0 ? s->nfree : 1);
    s->free_idx = cs_malloc(nf * sizeof *s->free_idx);
    s->fixed_idx = cs_malloc((n - (size_t)s->nfree + 1) * sizeof *s->fixed_idx);
    s->diag = cs_malloc(nf * sizeof *s->diag);
    s->d = cs_malloc(nf * sizeof *s->d);
    s->v = cs_malloc(nf * sizeof *s->v);
    s->w = cs_malloc(nf * sizeof *s->w);
    s->g = cs_calloc(n, sizeof *s->g);
    s->xt = cs_malloc(n * sizeof *s->xt);
    if (s->model.shift_scale) s->scale = cs_malloc(nf * sizeof *s->scale);
    if (!s->free_idx || !s->fixed_idx || !s->diag || !s->d || !s->v || !s->w || !s->g || !s->xt ||
        (s->model.shift_scale && !s->scale))
        return cs_error_set(err, CS_ERR_NOMEM, "newton: cannot allocate vectors for %lld variables",
                            (long long)s->n);
    int64_t k = 0, m = 0;
    for (int64_t i = 0; i < s->n; ++i) {
        if (!fixed || !fixed[i]) s->free_idx[k++] = i;
        else s->fixed_idx[m++] = i;
    }
    return CS_OK;
}

/* M_ff from the model's optional diagonal scale (positive, finite), and its mean. */
static cs_status setup_scale(cs_newton *s, cs_error *err)
{
    s->scale_mean = 1.0;
    if (!s->scale || s->nfree == 0) return CS_OK;
    double sum = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k) {
        double v = s->model.shift_scale[s->free_idx[k]];
        if (!(isfinite(v) && v > 0))
            return cs_error_set(err, CS_ERR_INVALID, "newton: model.shift_scale[%lld] = %g must be finite and > 0",
                                (long long)s->free_idx[k], v);
        s->scale[k] = v;
        sum += v;
    }
    s->scale_mean = sum / (double)s->nfree;
    return CS_OK;
}

/* The model's pattern, the reduced matrix H_ff and its symbolic analysis (done once). */
static cs_status setup_matrices(cs_newton *s, const bool *fixed, cs_error *err)
{
    s->h = s->model.hessian_pattern(s->model.ctx, err);
    if (!s->h) {
        if (err && err->status == CS_OK)
            cs_error_set(err, CS_ERR_INVALID, "newton: model.hessian_pattern returned NULL");
        return err ? err->status : CS_ERR_INVALID;
    }
    if (s->h->n != s->n)
        return cs_error_set(err, CS_ERR_INVALID, "newton: Hessian pattern is %lld x %lld, model.nvars = %lld",
                            (long long)s->h->n, (long long)s->h->n, (long long)s->n);
    if (s->nfree == 0) return CS_OK;
    bool *keep = cs_malloc((size_t)s->n * sizeof *keep);
    if (!keep) return cs_error_set(err, CS_ERR_NOMEM, "newton: cannot allocate the free-variable mask");
    for (int64_t i = 0; i < s->n; ++i) keep[i] = !fixed || !fixed[i];
    s->hf = cs_sparse_submatrix(s->h, keep, &s->map, err);
    cs_free(keep);
    if (!s->hf) return err ? err->status : CS_ERR_NOMEM;
    for (int64_t k = 0; k < s->nfree; ++k) s->diag[k] = cs_sparse_find(s->hf, k, k);
    cs_cholesky_def cdef = cs_cholesky_def_default();
    s->chol = cs_cholesky_create(&cdef, err);
    if (!s->chol) return err ? err->status : CS_ERR_NOMEM;
    return cs_cholesky_analyze(s->chol, s->hf, err);
}

cs_newton *cs_newton_create(const cs_model *model, const bool *fixed, const cs_newton_def *def,
                            cs_error *err)
{
    cs_error_clear(err);
    cs_newton_def d = def ? *def : cs_newton_def_default();
    if (check_model(model, err) != CS_OK || check_def(&d, err) != CS_OK) return NULL;
    cs_newton *s = cs_calloc(1, sizeof *s);
    if (!s) {
        cs_error_set(err, CS_ERR_NOMEM, "newton: cannot allocate the solver");
        return NULL;
    }
    s->model = *model;
    s->def = d;
    s->n = model->nvars;
    for (int64_t i = 0; i < s->n; ++i) s->nfree += !fixed || !fixed[i];
    if (alloc_vectors(s, fixed, err) != CS_OK || setup_scale(s, err) != CS_OK ||
        setup_matrices(s, fixed, err) != CS_OK)
        cs_newton_destroy(&s);
    return s;
}

cs_status cs_newton_set_def(cs_newton *s, const cs_newton_def *def, cs_error *err)
{
    if (!s || !def) return cs_error_set(err, CS_ERR_INVALID, "newton: NULL solver or def");
    cs_status st = check_def(def, err);
    if (st == CS_OK) s->def = *def;
    return st;
}

cs_newton_def cs_newton_get_def(const cs_newton *s)
{
    CS_ASSERT(s);
    return s->def;
}

cs_status cs_newton_set_stopping(cs_newton *s, int max_iter, double gtol_rel, double gtol_abs, cs_error *err)
{
    if (!s) return cs_error_set(err, CS_ERR_INVALID, "newton: NULL solver");
    cs_newton_def d = s->def;
    d.max_iter = max_iter, d.gtol_rel = gtol_rel, d.gtol_abs = gtol_abs;
    return cs_newton_set_def(s, &d, err);
}

/* ---- model evaluations ------------------------------------------------------------- */

/* A callback's status as ours: errors keep the model's message (or get one). */
static cs_status callback_status(cs_status st, const char *name, cs_error *err)
{
    if (st == CS_OK) return CS_OK;
    if (st > 0)
        return cs_error_set(err, CS_ERR_INVALID, "newton: model.%s returned warning status %s",
                            name, cs_status_name(st));
    if (err && err->status == CS_OK)
        cs_error_set(err, st, "newton: model.%s failed (%s)", name, cs_status_name(st));
    return st;
}

static cs_status eval_energy(cs_newton *s, const double *x, double *e, cs_newton_report *rep,
                             cs_error *err)
{
    double t0 = cs_clock_seconds();
    cs_status st = s->model.energy(s->model.ctx, x, e, err);
    rep->seconds_energy += cs_clock_seconds() - t0;
    return callback_status(st, "energy", err);
}

static double max_abs_free(const cs_newton *s, const double *v)
{
    double big = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k) big = fmax(big, fabs(v[s->free_idx[k]]));
    return big;
}

/* Euclidean norm of the free entries, scaled by the largest one so that finite entries
 * above 1e154 do not overflow the sum of squares (an infinite norm would pass the relative
 * stopping test). Infinite only when the norm itself exceeds the double range. */
static double free_norm(const cs_newton *s, const double *v)
{
    double big = max_abs_free(s, v), sum = 0.0;
    if (!(big > 0.0) || !isfinite(big)) return big;
    for (int64_t k = 0; k < s->nfree; ++k) {
        double r = v[s->free_idx[k]] / big;
        sum += r * r;
    }
    return big * sqrt(sum);
}

static cs_status check_hessian(cs_newton *s, cs_error *err);

/* Gradient at x into s->g and its free norm into rep->grad_norm (with the model's
 * gradient_hessian, also the Hessian at x: s->h_at_x). */
static cs_status eval_gradient(cs_newton *s, const double *x, cs_newton_report *rep, cs_error *err)
{
    double t0 = cs_clock_seconds();
    cs_status st;
    if (s->model.gradient_hessian) {
        cs_sparse_zero(s->h);
        st = callback_status(s->model.gradient_hessian(s->model.ctx, x, s->g, s->h, err), "gradient_hessian", err);
        if (st == CS_OK) st = check_hessian(s, err);
    } else {
        st = callback_status(s->model.gradient(s->model.ctx, x, s->g, err), "gradient", err);
    }
    rep->seconds_assembly += cs_clock_seconds() - t0;
    if (st != CS_OK) return st;
    if (!cs_all_finite(s->g, (size_t)s->n))
        return cs_error_set(err, CS_ERR_NUMERIC, "newton: gradient has NaN or Inf entries");
    rep->grad_norm = free_norm(s, s->g);
    if (!isfinite(rep->grad_norm))
        return cs_error_set(err, CS_ERR_NUMERIC, "newton: the gradient norm overflows (entries up to %g)",
                            max_abs_free(s, s->g));
    return CS_OK;
}

/* Hessian at x into s->h and its free part into s->hf. */
static cs_status assemble(cs_newton *s, const double *x, cs_newton_report *rep, cs_error *err)
{
    double t0 = cs_clock_seconds();
    cs_sparse_zero(s->h);
    cs_status st = callback_status(s->model.hessian(s->model.ctx, x, s->h, err), "hessian", err);
    rep->seconds_assembly += cs_clock_seconds() - t0;
    return st == CS_OK ? check_hessian(s, err) : st;
}

/* The freshly assembled s->h: finite, copied to H_ff, marked as being at the current point. */
static cs_status check_hessian(cs_newton *s, cs_error *err)
{
    if (!cs_all_finite(s->h->values, (size_t)s->h->nnz))
        return cs_error_set(err, CS_ERR_NUMERIC, "newton: Hessian has NaN or Inf entries");
    if (s->hf) cs_sparse_submatrix_update(s->h, s->map, s->hf);
    s->h_at_x = true;
    s->unshifted = -1;
    return CS_OK;
}

/* ---- one Newton iteration ---------------------------------------------------------- */

static double mean_abs_diag(const cs_newton *s)
{
    double sum = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k)
        if (s->diag[k] >= 0) sum += fabs(s->hf->values[s->diag[k]]);
    return sum / (double)s->nfree;
}

static cs_status factor_with_shift(cs_newton *s, double tau, cs_error *err)
{
    if (s->scale) return cs_cholesky_factor_diag(s->chol, s->hf, tau, s->scale, err);
    return cs_cholesky_factor(s->chol, s->hf, tau, err);
}

/* Factor H_ff, or H_ff + tau*M_ff with the smallest tau of the sequence tau0*growth^k that
 * makes it positive definite (N&W Algorithm 3.3). tau0 is relative to the Hessian's scale
 * (mean |diag|, divided by mean M so that tau*M has that scale) times the adaptive floor
 * (adapt_floor); starting from the last successful tau / growth saves the failed
 * factorizations of the previous iterations. */
static cs_status factor_shifted(cs_newton *s, double *tau_used, cs_error *err)
{
    *tau_used = 0.0;
    cs_status st = cs_cholesky_factor(s->chol, s->hf, 0.0, err);
    s->unshifted = st == CS_OK;
    if (st != CS_NOT_POSDEF || s->def.stop_on_indefinite) return st; /* step() reports the stop */
    double tau = fmax(s->def.shift_initial * s->shift_floor * mean_abs_diag(s) / s->scale_mean,
                      s->tau_last / s->def.shift_growth);
    if (!(tau > 0)) tau = s->def.shift_initial; /* zero diagonal: no scale to go by */
    for (int k = 0; k <= s->def.max_shifts; ++k, tau *= s->def.shift_growth) {
        st = factor_with_shift(s, tau, err);
        if (st != CS_NOT_POSDEF) {
            if (st == CS_OK) *tau_used = s->tau_last = tau;
            return st;
        }
    }
    return cs_error_set(err, CS_NOT_POSDEF, "newton: Hessian still indefinite after %d shifts (tau = %g)",
                        s->def.max_shifts, tau / s->def.shift_growth);
}

/* d_f = -(factored matrix)^{-1} g_f; returns the slope g_f . d_f (< 0). */
static cs_status direction(cs_newton *s, double *slope, cs_error *err)
{
    for (int64_t k = 0; k < s->nfree; ++k) s->d[k] = -s->g[s->free_idx[k]];
    cs_status st = cs_cholesky_solve(s->chol, s->d, s->d, err);
    if (st != CS_OK) return st;
    double gd = 0.0, dd = 0.0, gg = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k) {
        double gk = s->g[s->free_idx[k]];
        gd += gk * s->d[k];
        dd += s->d[k] * s->d[k];
        gg += gk * gk;
    }
    *slope = gd;
    if (gd < 0) return CS_OK;
    /* Not a descent direction (only round-off on a nearly singular matrix can do this):
     * steepest descent, with the Newton step's length when that is meaningful. */
    double len = (isfinite(dd) && dd > 0) ? sqrt(dd) : 1.0;
    double scale = len / sqrt(gg);
    for (int64_t k = 0; k < s->nfree; ++k) s->d[k] = -scale * s->g[s->free_idx[k]];
    *slope = -scale * gg;
    return CS_OK;
}

static double dot_free(const cs_newton *s, const double *a, const double *b)
{
    double sum = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k) sum += a[k] * b[k];
    return sum;
}

/* Direction of negative curvature for an indefinite Hessian (Moré & Sorensen, "On the use of
 * directions of negative curvature in a modified Newton method", Math. Prog. 16, 1979): a
 * few steps of inverse iteration with the shifted factorization (H + τM)⁻¹ already at hand
 * converge to the eigenvector of the most negative eigenvalue. If its Rayleigh quotient
 * with the unshifted H is negative, d += β v with g·v <= 0 and β = max(|d|, 1e-3 |x_f|):
 * near a symmetric saddle g and hence the Newton step vanish, and only the absolute length
 * lets the iterate leave it; the line search then shortens the step as needed. */
static void add_negative_curvature(cs_newton *s, const double *x, double *slope)
{
    double dn = sqrt(dot_free(s, s->d, s->d)), xn = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k) {
        /* Start away from the Newton direction's span only: a fixed, irregular vector. */
        double h = sin(12.9898 * (double)(k + 1)) * 43758.5453;
        s->v[k] = (dn > 0 ? s->d[k] / dn : 0.0) + (h - floor(h) - 0.5);
        xn += x[s->free_idx[k]] * x[s->free_idx[k]];
    }
    for (int it = 0; it < 4; ++it) {
        double vn = sqrt(dot_free(s, s->v, s->v));
        for (int64_t k = 0; k < s->nfree; ++k) s->v[k] /= vn;
        if (cs_cholesky_solve(s->chol, s->v, s->v, NULL) != CS_OK) return;
    }
    double vn = sqrt(dot_free(s, s->v, s->v));
    if (!(vn > 0) || !isfinite(vn)) return;
    for (int64_t k = 0; k < s->nfree; ++k) s->v[k] /= vn;
    cs_sparse_matvec(s->hf, s->v, s->w);
    if (dot_free(s, s->v, s->w) >= 0.0) return;
    double gv = 0.0, gn = 0.0, hv = 0.0;
    for (int64_t k = 0; k < s->nfree; ++k) {
        double gk = s->g[s->free_idx[k]];
        gv += gk * s->v[k], gn += gk * gk;
        if (s->def.escape_hint) hv += s->def.escape_hint[s->free_idx[k]] * s->v[k];
    }
    /* Descent picks the sign, except at a (numerically) symmetric saddle, where g ⟂ v and
     * the caller's hint chooses the branch (e.g. up or down for a buckling structure). */
    double sign = gv > 0 ? -1.0 : 1.0, beta = fmax(dn, 1e-3 * sqrt(xn / (double)s->nfree));
    if (s->def.escape_hint && fabs(gv) <= 1e-6 * sqrt(gn) && hv != 0.0) sign = hv > 0 ? 1.0 : -1.0;
    for (int64_t k = 0; k < s->nfree; ++k) s->d[k] += sign * beta * s->v[k];
    *slope += sign * beta * gv;
}

/* s->xt = x + alpha*d (fixed entries copied from x). */
static void straight_point(cs_newton *s, const double *x, double alpha)
{
    memcpy(s->xt, x, (size_t)s->n * sizeof *x);
    for (int64_t k = 0; k < s->nfree; ++k) s->xt[s->free_idx[k]] = x[s->free_idx[k]] + alpha * s->d[k];
}

/* s->xt = x + alpha*d on the free variables (then the model's retraction); returns whether any
 * entry changed. A failing retraction leaves the straight point. */
static bool trial_point(cs_newton *s, const double *x, double alpha)
{
    straight_point(s, x, alpha);
    if (s->model.retract && s->model.retract(s->model.ctx, x, s->xt, NULL) != CS_OK) straight_point(s, x, alpha);
    /* The solver's fixed variables stay, whatever the model's retraction knows of them. */
    for (int64_t k = 0; k < s->n - s->nfree; ++k) s->xt[s->fixed_idx[k]] = x[s->fixed_idx[k]];
    bool moved = false;
    for (int64_t k = 0; k < s->nfree; ++k) moved |= s->xt[s->free_idx[k]] != x[s->free_idx[k]];
    return moved;
}

/* Trial point at alpha and its energy (NaN/Inf outside the model's domain). */
static cs_status trial_energy(cs_newton *s, const double *x, double alpha, double *e, bool *moved,
                              cs_newton_report *rep, cs_error *err)
{
    *moved = trial_point(s, x, alpha);
    return eval_energy(s, s->xt, e, rep, err);
}

/* The full step's trial point (alpha = 1), when already evaluated: its energy and whether it moved. */
typedef struct trial {
    bool known, moved;
    double e;
} trial;

/* Is e an Armijo decrease (N&W eq. 3.4) for the step alpha? The absolute slack
 * 1e-14*max(1, |E|) accepts steps whose energy change is below the round-off of E, which near the
 * minimum would otherwise look like a failed decrease. */
static bool sufficient(const cs_newton *s, double e0, double slope, double alpha, double e)
{
    return isfinite(e) && e <= e0 + s->def.armijo_c1 * alpha * slope + 1e-14 * fmax(1.0, fabs(e0));
}

/* After a full step was accepted from a shifted Hessian: double alpha while the energy keeps
 * falling (and stays an Armijo decrease), at most max_expansions times, and leave s->xt at the
 * best point. Why: the shift that makes an indefinite Hessian definite fixes the step's length,
 * not the energy; next to a fold or a saddle it is far larger than the soft modes' curvature and
 * damps them, and the iterates crawl (an extrapolation phase as in N&W Algorithm 3.5). */
static cs_status expand(cs_newton *s, const double *x, double e0, double slope, double *alpha, double *e_new,
                        bool *moved, cs_newton_report *rep, cs_error *err)
{
    double last = *alpha;
    for (int k = 0; k < s->def.max_expansions; ++k) {
        double a = 2.0 * *alpha, e;
        bool mv;
        cs_status st = trial_energy(s, x, a, &e, &mv, rep, err);
        if (st != CS_OK) return st;
        last = a;
        if (!(sufficient(s, e0, slope, a, e) && e < *e_new)) break;
        *alpha = a, *e_new = e, *moved = mv;
    }
    if (last != *alpha) *moved = trial_point(s, x, *alpha);
    return CS_OK;
}

/* Armijo backtracking by halving from alpha = 1 (a NaN/Inf trial energy counts as a failed
 * trial; the full step's trial may be known already, with s->xt at it), then the extrapolation
 * above when the Hessian was shifted and alpha = 1 passed. */
static cs_status line_search(cs_newton *s, const double *x, double e0, double slope, bool shifted, const trial *full,
                             double *alpha, double *e_new, bool *moved, cs_newton_report *rep, cs_error *err)
{
    double a = 1.0;
    for (int k = 0; k <= s->def.max_backtracks; ++k, a *= 0.5) {
        double e = full->e;
        *moved = full->moved;
        cs_status st = k == 0 && full->known ? CS_OK : trial_energy(s, x, a, &e, moved, rep, err);
        if (st != CS_OK) return st;
        if (sufficient(s, e0, slope, a, e)) {
            *alpha = a;
            *e_new = e;
            return k == 0 && shifted ? expand(s, x, e0, slope, alpha, e_new, moved, rep, err) : CS_OK;
        }
    }
    return cs_error_set(err, CS_STALLED, "newton: no sufficient decrease after %d halvings (|g| = %g)",
                        s->def.max_backtracks, rep->grad_norm);
}

/* A shifted step whose full length fails the Armijo test: raise the shift by damping_growth and
 * solve again, up to max_dampings times, before the line search shortens the step (Levenberg–
 * Marquardt damping, the trust-region step of N&W §4.3, Theorem 4.1: a larger shift is a smaller
 * trust region). Why: cutting alpha shortens every component of d alike, the stiff modes' full
 * Newton correction too, and through a snap-through the iterates then crawl with alpha ~1e-3 while
 * |g| grows; a larger shift shortens only the modes whose curvature is below it. The next
 * iteration's shift search starts from this shift / shift_growth, as after any shifted step. */
static cs_status damp(cs_newton *s, const double *x, double *tau, double *slope, trial *full, cs_newton_report *rep,
                      cs_error *err)
{
    for (int k = 0; k < s->def.max_dampings; ++k) {
        cs_status st = trial_energy(s, x, 1.0, &full->e, &full->moved, rep, err);
        full->known = st == CS_OK;
        if (st != CS_OK || sufficient(s, rep->energy, *slope, 1.0, full->e)) return st;
        full->known = false;
        double t = *tau * s->def.damping_growth;
        st = factor_with_shift(s, t, err);
        if (st == CS_OK) st = direction(s, slope, err);
        if (st != CS_OK) return st; /* a shift above a successful one cannot lose definiteness */
        *tau = s->tau_last = t;
    }
    return CS_OK;
}

/* Is the unshifted Newton step below round-off, |d| <= step_tol max(|x_f|, 1) (max norms)?
 * Then no iteration can improve x: the gradient sits at its floating-point floor (e.g. a
 * stress-free state, where the energy is ~0 and the decrement test has no scale). */
static bool tiny_step(const cs_newton *s, const double *x)
{
    double dmax = 0.0, xmax = 1.0;
    for (int64_t k = 0; k < s->nfree; ++k) {
        dmax = fmax(dmax, fabs(s->d[k]));
        xmax = fmax(xmax, fabs(x[s->free_idx[k]]));
    }
    return dmax <= s->def.step_tol * xmax;
}

/* After a shifted step: one lengthened growth² times or more was over-damped (the shift, scaled
 * by the stiff diagonal, dwarfs the soft modes' curvature, e.g. next to a fold), so the next shift
 * search may start lower; one that backtracked raises the start again. */
static void adapt_floor(cs_newton *s, double tau, double alpha)
{
    double g = s->def.shift_growth;
    if (tau > 0.0 && alpha >= g * g) s->shift_floor = fmax(s->def.shift_floor_min, s->shift_floor / g);
    else if (tau > 0.0 && alpha < 1.0) s->shift_floor = fmin(1.0, s->shift_floor * g);
}

/* One iteration from x (energy rep->energy, gradient s->g): Hessian, factorization,
 * direction, line search, then accept() and the new gradient. *done is set when the
 * (possibly shifted) Newton step predicts an energy decrease -g·d below energy_tol·|E|: the
 * remaining correction is below what the energy can resolve (Newton decrement test,
 * Boyd & Vandenberghe, Convex Optimization, §9.5.1), typically the round-off floor of
 * stiff problems where |g| cannot reach a relative tolerance. */
static cs_status step(cs_newton *s, double *x, cs_newton_report *rep, bool *done, cs_error *err)
{
    double tau = 0.0, slope = 0.0, alpha = 0.0, e_new = 0.0;
    bool moved = false;
    cs_status st = s->h_at_x ? CS_OK : assemble(s, x, rep, err);
    if (st == CS_OK) st = factor_shifted(s, &tau, err);
    if (st == CS_NOT_POSDEF && s->def.stop_on_indefinite && s->unshifted == 0) {
        rep->indefinite_stop = true;
        return cs_error_set(err, CS_NOT_POSDEF, "newton: indefinite Hessian at iteration %d (|g| = %g)",
                            rep->iterations, rep->grad_norm);
    }
    if (st == CS_OK) st = direction(s, &slope, err);
    if (st == CS_OK && tau > 0.0 && s->def.negative_curvature) add_negative_curvature(s, x, &slope);
    *done = st == CS_OK && (-slope <= s->def.energy_tol * fabs(rep->energy) || (tau == 0.0 && tiny_step(s, x)));
    trial full = {false, false, NAN};
    if (st == CS_OK && tau > 0.0 && !*done) st = damp(s, x, &tau, &slope, &full, rep, err);
    if (st == CS_OK) st = line_search(s, x, rep->energy, slope, tau > 0.0, &full, &alpha, &e_new, &moved, rep, err);
    if (st != CS_OK) return st;
    adapt_floor(s, tau, alpha);
    memcpy(x, s->xt, (size_t)s->n * sizeof *x);
    s->h_at_x = false;
    rep->energy = e_new;
    rep->iterations += 1;
    rep->shifted_iterations += tau > 0;
    if (s->model.accept)
        st = callback_status(s->model.accept(s->model.ctx, x, err), "accept", err);
    if (st == CS_OK) st = eval_gradient(s, x, rep, err);
    if (st != CS_OK) return st;
    if (s->def.verbose)
        fprintf(stderr, "newton %4d  E %.12g  |g| %.3e  alpha %.3e  tau %.3e\n", rep->iterations,
                rep->energy, rep->grad_norm, alpha, tau);
    if (s->def.iteration) s->def.iteration(s->def.iteration_ctx, rep->iterations, rep->energy, rep->grad_norm);
    /* A step too small to change x in floating point would repeat forever. */
    if (!moved && !*done)
        return cs_error_set(err, CS_STALLED, "newton: step below round-off with |g| = %g", rep->grad_norm);
    return CS_OK;
}

/* Iterate until |g_f| <= max(gtol_abs, gtol_rel*|g_f(x0)|) or the Newton decrement test
 * of step() holds; CS_OK only in those cases. */
static cs_status iterate(cs_newton *s, double *x, cs_newton_report *rep, cs_error *err)
{
    double tol = fmax(s->def.gtol_abs, s->def.gtol_rel * rep->grad_norm0);
    for (;;) {
        /* a non-finite energy or gradient norm is never converged (it would pass a relative test) */
        if (!isfinite(rep->energy) || !isfinite(rep->grad_norm) || !isfinite(tol))
            return cs_error_set(err, CS_ERR_NUMERIC, "newton: energy %g or gradient norm %g is not finite",
                                rep->energy, rep->grad_norm);
        if (rep->grad_norm <= tol) return CS_OK;
        if (rep->iterations >= s->def.max_iter)
            return cs_error_set(err, CS_NOT_CONVERGED, "newton: %d iterations, |g| = %g > tol %g",
                                rep->iterations, rep->grad_norm, tol);
        if (s->def.cancel && s->def.cancel(s->def.cancel_ctx)) {
            rep->cancelled = true;
            return cs_error_set(err, CS_NOT_CONVERGED, "newton: cancelled after %d iterations", rep->iterations);
        }
        bool done = false;
        cs_status st = step(s, x, rep, &done, err);
        if (st != CS_OK) return st;
        if (done) return CS_OK;
    }
}

/* ---- solve ------------------------------------------------------------------------- */

/* accept() once (the model may update frames or re-base x), then energy and gradient. */
static cs_status start(cs_newton *s, double *x, cs_newton_report *rep, cs_error *err)
{
    cs_status st = CS_OK;
    if (s->model.accept) st = callback_status(s->model.accept(s->model.ctx, x, err), "accept", err);
    if (st == CS_OK) st = eval_energy(s, x, &rep->energy, rep, err);
    if (st == CS_OK && !isfinite(rep->energy))
        st = cs_error_set(err, CS_ERR_NUMERIC, "newton: energy at the initial point is %g", rep->energy);
    if (st == CS_OK) st = eval_gradient(s, x, rep, err);
    rep->grad_norm0 = rep->grad_norm;
    return st;
}

/* Stability at the final point: does the unshifted H_ff factor? That factorization stays
 * in s->chol for cs_newton_solve_last. */
static cs_status finish(cs_newton *s, const double *x, cs_newton_report *rep, cs_error *err)
{
    cs_status st = s->h_at_x ? CS_OK : assemble(s, x, rep, err);
    if (st != CS_OK) return st;
    if (s->nfree == 0) {
        s->unshifted = 1;
    } else if (s->unshifted < 0) {
        st = cs_cholesky_factor(s->chol, s->hf, 0.0, err);
        if (st < 0) return st;
        s->unshifted = st == CS_OK;
    }
    rep->stable = s->unshifted == 1;
    s->solved = true;
    return CS_OK;
}

static cs_status run(cs_newton *s, double *x, bool iterations, cs_newton_report *report, cs_error *err)
{
    cs_error_clear(err);
    cs_newton_report rep;
    memset(&rep, 0, sizeof rep);
    if (!s || !x) return cs_error_set(err, CS_ERR_INVALID, "newton: NULL solver or x");
    if (!cs_all_finite(x, (size_t)s->n))
        return cs_error_set(err, CS_ERR_INVALID, "newton: x has NaN or Inf entries");
    double t0 = cs_clock_seconds(), f0 = cs_cholesky_factor_seconds(s->chol);
    int64_t c0 = cs_cholesky_factor_count(s->chol);
    s->tau_last = 0.0;
    s->shift_floor = 1.0;
    s->h_at_x = false;
    s->unshifted = -1;
    s->solved = false;
    cs_status st = start(s, x, &rep, err);
    if (st >= 0 && iterations) st = iterate(s, x, &rep, err);
    if (st >= 0) {
        cs_status fin = finish(s, x, &rep, err);
        if (fin < 0) st = fin;
    }
    rep.status = st;
    rep.seconds_total = cs_clock_seconds() - t0;
    rep.seconds_factor = cs_cholesky_factor_seconds(s->chol) - f0;
    rep.factorizations = cs_cholesky_factor_count(s->chol) - c0;
    if (report) *report = rep;
    return st;
}

cs_status cs_newton_solve(cs_newton *s, double *x, cs_newton_report *report, cs_error *err)
{
    return run(s, x, true, report, err);
}

cs_status cs_newton_factor_at(cs_newton *s, double *x, cs_newton_report *report, cs_error *err)
{
    return run(s, x, false, report, err);
}

cs_status cs_newton_solve_last(cs_newton *s, const double *b, double *y, cs_error *err)
{
    if (!s || !b || !y) return cs_error_set(err, CS_ERR_INVALID, "newton: NULL solver, b or y");
    if (!s->solved) return cs_error_set(err, CS_ERR_INVALID, "newton: solve_last before a solve");
    if (!cs_all_finite(b, (size_t)s->n))
        return cs_error_set(err, CS_ERR_INVALID, "newton: b has NaN or Inf entries");
    if (s->unshifted != 1)
        return cs_error_set(err, CS_NOT_POSDEF, "newton: the final reduced Hessian is not positive definite");
    for (int64_t k = 0; k < s->nfree; ++k) s->d[k] = b[s->free_idx[k]]; /* before y: b may alias y */
    memset(y, 0, (size_t)s->n * sizeof *y);
    if (s->nfree == 0) return CS_OK;
    cs_status st = cs_cholesky_solve(s->chol, s->d, s->d, err);
    if (st != CS_OK) return st;
    for (int64_t k = 0; k < s->nfree; ++k) y[s->free_idx[k]] = s->d[k];
    return CS_OK;
}

const cs_sparse *cs_newton_hessian(const cs_newton *s) { return s ? s->h : NULL; }

const double *cs_newton_gradient(const cs_newton *s) { return s ? s->g : NULL; }
