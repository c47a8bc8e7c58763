/* The rest-curvature regularizer R_κ of C-shell design optimization (thesis Appendix A.6,
 * eq. A.3, second term; include/cshell/design_terms.h, docs/equations.md "Design optimization"):
 *   R_κ(p) = 1/(2 κ̄0) p_κᵀ L p_κ,
 * L the combinatorial Laplacian of the rods' vertex paths, so p_κᵀ L p_κ = Σ over neighbouring
 * vertices (u, v) of |κ̄_u − κ̄_v|². The path of a rod runs over the interior vertices 1..N−1 of
 * each of its segments and, where the curve goes on through a joint, from vertex N−1 of the
 * arriving segment to vertex 1 of the leaving one: the two ends of their shared joint edge
 * (include/cshell/linkage.h), consecutive vertices of the rod; a closed curve's path closes through
 * its first node the same way. The rest vector p is that of
 * cs_design_rest_params: per segment [l̄ (N) | κ̄ (2 per interior vertex) | m̄ | s]. */
#include <math.h>
#include <string.h>

#include "cshell/design_terms.h"

/* n must be the length of the design's rest vector or of the linkage's rest parameters (the same
 * segment blocks without the joint positions). */
static cs_status check_len(const cs_design *d, int64_t n, cs_error *err)
{
    if (!d) return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: NULL design");
    int64_t N = cs_design_edges_per_segment(d), want = cs_design_rest_nparams(d, N);
    int64_t segs = (5 * N - 3) * cs_design_nsegments(d);
    if (n != want && n != segs)
        return cs_error_set(err, CS_ERR_INVALID,
                            "curvature regularizer: rest vector has %lld entries, expected %lld (rest map) or %lld "
                            "(linkage rest parameters; edges_per_segment %lld)",
                            (long long)n, (long long)want, (long long)segs, (long long)N);
    return CS_OK;
}

/* y = L x on the curvature entries (0 elsewhere); returns x_κᵀ L x_κ = Σ |x_u − x_v|². */
static double apply_laplacian(const cs_design *d, const double *x, int64_t n, double *y)
{
    int64_t N = cs_design_edges_per_segment(d), ns = cs_design_nsegments(d), blk = 5 * N - 3;
    memset(y, 0, sizeof(double) * (size_t)n);
    double sum = 0;
    for (int64_t s = 0, first = 0, prev = -1; s < ns; ++s) {
        int64_t c0, c1 = -1;
        cs_design_segment(d, s, &c0, NULL, NULL);
        if (c0 != prev) first = s, prev = c0; /* the curve's first segment */
        if (s + 1 < ns) cs_design_segment(d, s + 1, &c1, NULL, NULL);
        int64_t k0 = blk * s + N; /* κ̄ of vertex i at k0 + 2 (i − 1) */
        for (int64_t i = 1; i <= N - 1; ++i) {
            int64_t u = k0 + 2 * (i - 1), v;
            if (i < N - 1) v = u + 2;
            else if (c1 == c0) v = blk * (s + 1) + N; /* vertex 1 of the leaving segment */
            else if (cs_design_curve_closed(d, c0)) v = blk * first + N; /* a closed curve goes on past its first node */
            else continue;
            for (int c = 0; c < 2; ++c) {
                double diff = x[u + c] - x[v + c];
                y[u + c] += diff, y[v + c] -= diff, sum += diff * diff;
            }
        }
    }
    return sum;
}

static cs_status check_scale(double kappa0, cs_error *err)
{
    if (!(kappa0 > 0) || !isfinite(kappa0))
        return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: kappa0 = %g must be finite and > 0", kappa0);
    return CS_OK;
}

cs_status cs_curvature_reg_scale(const cs_design *d, const double *p, int64_t n, double *kappa0, cs_error *err)
{
    cs_status st = check_len(d, n, err);
    if (st != CS_OK) return st;
    if (!p || !kappa0) return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: NULL argument");
    int64_t N = cs_design_edges_per_segment(d), ns = cs_design_nsegments(d);
    double sum = 0;
    for (int64_t s = 0; s < ns; ++s)
        for (int64_t j = 0; j < N; ++j) sum += p[(5 * N - 3) * s + j];
    *kappa0 = sum / (double)ns;
    return CS_OK;
}

cs_status cs_curvature_reg_eval(const cs_design *d, const double *p, int64_t n, double kappa0, double *value,
                                double *grad, cs_error *err)
{
    cs_status st = check_len(d, n, err);
    if (st == CS_OK) st = check_scale(kappa0, err);
    if (st != CS_OK) return st;
    if (!p || !value) return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: NULL argument");
    if (!cs_all_finite(p, (size_t)n)) return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: p not finite");
    double *y = grad ? grad : cs_malloc(sizeof(double) * (size_t)n);
    if (!y) return cs_error_set(err, CS_ERR_NOMEM, "curvature regularizer: out of memory");
    *value = 0.5 * apply_laplacian(d, p, n, y) / kappa0;
    if (grad)
        for (int64_t i = 0; i < n; ++i) grad[i] /= kappa0;
    else
        cs_free(y);
    return CS_OK;
}

cs_status cs_curvature_reg_hvp(const cs_design *d, const double *v, int64_t n, double kappa0, double *hv,
                               cs_error *err)
{
    cs_status st = check_len(d, n, err);
    if (st == CS_OK) st = check_scale(kappa0, err);
    if (st != CS_OK) return st;
    if (!v || !hv) return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: NULL argument");
    apply_laplacian(d, v, n, hv);
    for (int64_t i = 0; i < n; ++i) hv[i] /= kappa0;
    return CS_OK;
}

/* Common entry of the q-level functions: checks, the rest vector length n and 2 n doubles of
 * scratch (freed by the caller). */
static cs_status q_level_begin(const cs_design *d, double kappa0, const void *out, int64_t *n, double **buf,
                               cs_error *err)
{
    *buf = NULL;
    if (!d || !out) return cs_error_set(err, CS_ERR_INVALID, "curvature regularizer: NULL argument");
    cs_status st = check_scale(kappa0, err);
    if (st != CS_OK) return st;
    *n = cs_design_rest_nparams(d, cs_design_edges_per_segment(d));
    *buf = cs_malloc(sizeof(double) * 2 * (size_t)*n);
    return *buf ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "curvature regularizer: out of memory");
}

cs_status cs_curvature_reg_eval_q(cs_design *d, const double *q, double kappa0, double *value, double *grad,
                                  cs_error *err)
{
    int64_t n;
    double *p;
    cs_status st = q_level_begin(d, kappa0, value, &n, &p, err);
    if (st == CS_OK) st = cs_design_rest_params(d, q, n, p, err);
    if (st == CS_OK) st = cs_curvature_reg_eval(d, p, n, kappa0, value, p + n, err);
    if (st == CS_OK && grad) st = cs_design_rest_vjp(d, q, p + n, n, grad, err);
    cs_free(p);
    return st;
}

cs_status cs_curvature_reg_gn_hvp_q(cs_design *d, const double *q, double kappa0, const double *v, double *hv,
                                    cs_error *err)
{
    int64_t n;
    double *dp;
    cs_status st = q_level_begin(d, kappa0, hv, &n, &dp, err);
    if (st == CS_OK) st = cs_design_rest_jvp(d, q, v, n, dp, err);
    if (st == CS_OK) st = cs_curvature_reg_hvp(d, dp, n, kappa0, dp + n, err);
    if (st == CS_OK) st = cs_design_rest_vjp(d, q, dp + n, n, hv, err);
    cs_free(dp);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* As a design term (cshell/design_opt.h): p is the linkage's rest parameters. */

static cs_status term_eval(void *ctx, const double *q, const double *p, double *value, double *gq, double *gp,
                           cs_error *err)
{
    (void)q, (void)gq;
    const cs_curvature_reg_term *t = ctx;
    int64_t n = (5 * cs_design_edges_per_segment(t->design) - 3) * cs_design_nsegments(t->design);
    if (!gp) return cs_curvature_reg_eval(t->design, p, n, t->kappa0, value, NULL, err);
    double *g = cs_malloc(sizeof(double) * (size_t)n);
    if (!g) return cs_error_set(err, CS_ERR_NOMEM, "curvature regularizer: out of memory");
    cs_status st = cs_curvature_reg_eval(t->design, p, n, t->kappa0, value, g, err);
    for (int64_t i = 0; st == CS_OK && i < n; ++i) gp[i] += g[i];
    cs_free(g);
    return st;
}

static cs_status term_hvp(void *ctx, const double *q, const double *p, const double *dq, const double *dp, double *hq,
                          double *hp, cs_error *err)
{
    (void)q, (void)p, (void)dq, (void)hq;
    const cs_curvature_reg_term *t = ctx;
    int64_t n = (5 * cs_design_edges_per_segment(t->design) - 3) * cs_design_nsegments(t->design);
    double *h = cs_malloc(sizeof(double) * (size_t)n);
    if (!h) return cs_error_set(err, CS_ERR_NOMEM, "curvature regularizer: out of memory");
    cs_status st = cs_curvature_reg_hvp(t->design, dp, n, t->kappa0, h, err);
    for (int64_t i = 0; st == CS_OK && i < n; ++i) hp[i] += h[i];
    cs_free(h);
    return st;
}

cs_design_term cs_curvature_reg_design_term(cs_curvature_reg_term *ctx, double weight)
{
    CS_ASSERT(ctx && ctx->design);
    cs_design_term t = {ctx, term_eval, weight, term_hvp};
    return t;
}
