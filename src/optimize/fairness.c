/* The fairness regularizer R_ip of C-shell design optimization (thesis Appendix A.6, eq. A.3,
 * first term; include/cshell/design_terms.h, docs/equations.md "Design optimization").
 *
 * R_ip(q) = 1/(2 l0²) ‖L x(q) − x_f‖², x(q) = q_ip: the nodes, and for each segment a → b with
 * chord d = c_b − c_a, ℓ = |d|, e = d/ℓ, left normal n = J e (J the rotation by +90°), its k
 * control points x_i = c_a + f_i d + c⊥_i n, f_i = i/(k+1) (thesis §3.3). The map is nonlinear in
 * the nodes through n, so the gradient is J_xᵀ Lᵀ r / l0² (r = L x − x_f) and the Hessian
 *   H = J_xᵀ Lᵀ L J_x / l0² + Σ_i (Lᵀ r / l0²)_i · ∇² x_i,
 * whose second part comes from the offsets: for a weight w on a control point, w·x_i contains
 * c⊥_i φ(d) with φ(d) = w·n(d) = b·d/ℓ, b = Jᵀ w, so
 *   ∇φ = (b − (b·e) e)/ℓ,   ∇²φ = −(b dᵀ + d bᵀ + (b·d) I)/ℓ³ + 3 (b·d) d dᵀ/ℓ⁵. */
#include <math.h>
#include <string.h>

#include "cshell/design_terms.h"

struct cs_fairness {
    int64_t nnodes, nseg, k, nq, np;
    int64_t *seg_a, *seg_b;     /* nodes of every segment */
    int64_t *in_start, *in_adj; /* incoming neighbours of every point (CSR, np + 1 starts) */
    bool *fixed;                /* np */
    double *ref;                /* 2 np: x_f (fixed points at q_ref, 0 elsewhere) */
    double l0;
};

cs_fairness_def cs_fairness_def_default(void)
{
    cs_fairness_def d;
    memset(&d, 0, sizeof d);
    d.l0 = 1.0;
    return d;
}

void cs_fairness_destroy(cs_fairness **fp)
{
    if (!fp || !*fp) return;
    cs_fairness *f = *fp;
    cs_free(f->seg_a), cs_free(f->seg_b), cs_free(f->in_start), cs_free(f->in_adj), cs_free(f->fixed), cs_free(f->ref);
    cs_free(f);
    *fp = NULL;
}

int64_t cs_fairness_npoints(const cs_fairness *f) { return f->np; }
int64_t cs_fairness_nvars(const cs_fairness *f) { return f->nq; }
bool cs_fairness_fixed(const cs_fairness *f, int64_t point)
{
    CS_ASSERT(point >= 0 && point < f->np);
    return f->fixed[point];
}

/* Point index of position t in the point sequence of the curve whose segments start at s0. */
static int64_t curve_point(const cs_fairness *f, int64_t s0, int64_t t)
{
    int64_t s = s0 + t / (f->k + 1), i = t % (f->k + 1);
    if (i == 0) return f->seg_a[s];
    return f->nnodes + f->k * s + i - 1;
}

/* The incoming edges along every curve: counts into in_start[v + 1] (fill == NULL), else the
 * neighbours into in_adj at fill[v]. The curve's points in order are node, k control points, node,
 * …, node; each point receives an edge from each neighbour in that order unless it is one of the
 * curve's two end points or fixed by the user (f->fixed set before the count); a closed curve's
 * points, its first node included (its last point), have two neighbours each. */
static void curve_edges(cs_fairness *f, const cs_design *d, int64_t *fill)
{
    for (int64_t s0 = 0; s0 < f->nseg;) {
        int64_t c0, s1 = s0;
        cs_design_segment(d, s0, &c0, NULL, NULL);
        for (int64_t c; s1 + 1 < f->nseg && (cs_design_segment(d, s1 + 1, &c, NULL, NULL), c == c0);) ++s1;
        int64_t len = (s1 - s0 + 1) * (f->k + 1) + 1;
        bool closed = cs_design_curve_closed(d, c0); /* no end points: its last point is its first */
        for (int64_t t = 0; t + 1 < len; ++t) {
            int64_t u = curve_point(f, s0, t), v = t + 1 == len - 1 ? f->seg_b[s1] : curve_point(f, s0, t + 1);
            int64_t to[2] = {v, u}, from[2] = {u, v};
            bool keep[2] = {closed || t + 1 < len - 1, closed || t > 0};
            for (int e = 0; e < 2; ++e) {
                if (!keep[e] || f->fixed[to[e]]) continue;
                if (fill) f->in_adj[fill[to[e]]++] = from[e];
                else ++f->in_start[to[e] + 1];
            }
        }
        s0 = s1 + 1;
    }
}

/* Finite q with no coincident consecutive nodes. */
static cs_status check_q(const cs_fairness *f, const double *q, const char *what, cs_error *err)
{
    if (!q) return cs_error_set(err, CS_ERR_INVALID, "fairness: NULL %s", what);
    if (!cs_all_finite(q, (size_t)f->nq)) return cs_error_set(err, CS_ERR_INVALID, "fairness: %s not finite", what);
    for (int64_t s = 0; s < f->nseg; ++s) {
        int64_t a = f->seg_a[s], b = f->seg_b[s];
        if (!(hypot(q[2 * b] - q[2 * a], q[2 * b + 1] - q[2 * a + 1]) > 0))
            return cs_error_set(err, CS_ERR_INVALID, "fairness: %s: segment %lld: nodes %lld and %lld coincide", what,
                                (long long)s, (long long)a, (long long)b);
    }
    return CS_OK;
}

/* Chord frame of segment s: d, e, n, ℓ. */
static double chord(const cs_fairness *f, const double *q, int64_t s, double d[2], double e[2], double n[2])
{
    const double *ca = q + 2 * f->seg_a[s], *cb = q + 2 * f->seg_b[s];
    d[0] = cb[0] - ca[0], d[1] = cb[1] - ca[1];
    double l = hypot(d[0], d[1]);
    e[0] = d[0] / l, e[1] = d[1] / l, n[0] = -e[1], n[1] = e[0];
    return l;
}

/* x = q_ip(q). */
static void points(const cs_fairness *f, const double *q, double *x)
{
    memcpy(x, q, sizeof(double) * 2 * (size_t)f->nnodes);
    for (int64_t s = 0; s < f->nseg; ++s) {
        double d[2], e[2], n[2];
        chord(f, q, s, d, e, n);
        const double *ca = q + 2 * f->seg_a[s], *off = q + 2 * f->nnodes + f->k * s;
        for (int64_t i = 0; i < f->k; ++i) {
            double fi = (double)(i + 1) / (double)(f->k + 1), *xi = x + 2 * (f->nnodes + f->k * s + i);
            for (int c = 0; c < 2; ++c) xi[c] = ca[c] + fi * d[c] + off[i] * n[c];
        }
    }
}

/* dx = (∂x/∂q) dq: dx_i = dc_a + f_i dd + dc⊥_i n + c⊥_i dn, dn = (J dd − n (e·dd))/ℓ. */
static void points_jvp(const cs_fairness *f, const double *q, const double *dq, double *dx)
{
    memcpy(dx, dq, sizeof(double) * 2 * (size_t)f->nnodes);
    for (int64_t s = 0; s < f->nseg; ++s) {
        double d[2], e[2], n[2], l = chord(f, q, s, d, e, n);
        const double *dca = dq + 2 * f->seg_a[s], *dcb = dq + 2 * f->seg_b[s];
        double dd[2] = {dcb[0] - dca[0], dcb[1] - dca[1]}, ed = e[0] * dd[0] + e[1] * dd[1];
        double dn[2] = {(-dd[1] - n[0] * ed) / l, (dd[0] - n[1] * ed) / l};
        int64_t io = 2 * f->nnodes + f->k * s;
        for (int64_t i = 0; i < f->k; ++i) {
            double fi = (double)(i + 1) / (double)(f->k + 1), *xi = dx + 2 * (f->nnodes + f->k * s + i);
            for (int c = 0; c < 2; ++c) xi[c] = dca[c] + fi * dd[c] + dq[io + i] * n[c] + q[io + i] * dn[c];
        }
    }
}

/* gq = (∂x/∂q)ᵀ xb (overwritten). */
static void points_vjp(const cs_fairness *f, const double *q, const double *xb, double *gq)
{
    memcpy(gq, xb, sizeof(double) * 2 * (size_t)f->nnodes);
    memset(gq + 2 * f->nnodes, 0, sizeof(double) * (size_t)(f->nq - 2 * f->nnodes));
    for (int64_t s = 0; s < f->nseg; ++s) {
        double d[2], e[2], n[2], l = chord(f, q, s, d, e, n), db[2] = {0, 0}, nb[2] = {0, 0};
        int64_t a = f->seg_a[s], b = f->seg_b[s], io = 2 * f->nnodes + f->k * s;
        for (int64_t i = 0; i < f->k; ++i) {
            double fi = (double)(i + 1) / (double)(f->k + 1);
            const double *w = xb + 2 * (f->nnodes + f->k * s + i);
            gq[2 * a] += w[0], gq[2 * a + 1] += w[1];
            db[0] += fi * w[0], db[1] += fi * w[1];
            gq[io + i] = w[0] * n[0] + w[1] * n[1];
            nb[0] += q[io + i] * w[0], nb[1] += q[io + i] * w[1];
        }
        /* db += (∂n/∂d)ᵀ nb = (Jᵀ nb − e (n·nb))/ℓ, Jᵀ (x, y) = (y, −x) */
        double nn = n[0] * nb[0] + n[1] * nb[1];
        db[0] += (nb[1] - e[0] * nn) / l, db[1] += (-nb[0] - e[1] * nn) / l;
        gq[2 * b] += db[0], gq[2 * b + 1] += db[1], gq[2 * a] -= db[0], gq[2 * a + 1] -= db[1];
    }
}

/* hv += Σ_i w_i · (∇² x_i) v for point weights w (the offsets' curvature, see the top). */
static void points_curvature(const cs_fairness *f, const double *q, const double *w, const double *v, double *hv)
{
    for (int64_t s = 0; s < f->nseg; ++s) {
        double d[2], e[2], n[2], l = chord(f, q, s, d, e, n);
        int64_t a = f->seg_a[s], b = f->seg_b[s], io = 2 * f->nnodes + f->k * s;
        double dd[2] = {v[2 * b] - v[2 * a], v[2 * b + 1] - v[2 * a + 1]}, hd[2] = {0, 0};
        double l3 = l * l * l, l5 = l3 * l * l, ddd = d[0] * dd[0] + d[1] * dd[1];
        for (int64_t i = 0; i < f->k; ++i) {
            const double *wi = w + 2 * (f->nnodes + f->k * s + i);
            double bv[2] = {wi[1], -wi[0]}, be = bv[0] * e[0] + bv[1] * e[1];
            double bd = bv[0] * d[0] + bv[1] * d[1], bdd = bv[0] * dd[0] + bv[1] * dd[1];
            double gphi[2] = {(bv[0] - be * e[0]) / l, (bv[1] - be * e[1]) / l};
            hv[io + i] += gphi[0] * dd[0] + gphi[1] * dd[1];
            for (int c = 0; c < 2; ++c) {
                double h2 = -(bv[c] * ddd + d[c] * bdd + bd * dd[c]) / l3 + 3 * bd * ddd * d[c] / l5;
                hd[c] += v[io + i] * gphi[c] + q[io + i] * h2;
            }
        }
        hv[2 * b] += hd[0], hv[2 * b + 1] += hd[1], hv[2 * a] -= hd[0], hv[2 * a + 1] -= hd[1];
    }
}

/* y = L x − x_f (with_ref) or L x. */
static void laplacian(const cs_fairness *f, const double *x, bool with_ref, double *y)
{
    for (int64_t i = 0; i < f->np; ++i) {
        int64_t j0 = f->in_start[i], j1 = f->in_start[i + 1];
        for (int c = 0; c < 2; ++c) {
            double m = 0;
            for (int64_t j = j0; j < j1; ++j) m += x[2 * f->in_adj[j] + c];
            y[2 * i + c] = x[2 * i + c] - (j1 > j0 ? m / (double)(j1 - j0) : 0) - (with_ref ? f->ref[2 * i + c] : 0);
        }
    }
}

/* z = Lᵀ y · scale. */
static void laplacian_t(const cs_fairness *f, const double *y, double scale, double *z)
{
    for (int64_t i = 0; i < 2 * f->np; ++i) z[i] = scale * y[i];
    for (int64_t i = 0; i < f->np; ++i) {
        int64_t j0 = f->in_start[i], j1 = f->in_start[i + 1];
        for (int64_t j = j0; j < j1; ++j)
            for (int c = 0; c < 2; ++c) z[2 * f->in_adj[j] + c] -= scale * y[2 * i + c] / (double)(j1 - j0);
    }
}

cs_fairness *cs_fairness_create(const cs_design *d, const cs_fairness_def *def, cs_error *err)
{
    if (!d || !def) return cs_error_set(err, CS_ERR_INVALID, "fairness: NULL design or definition"), NULL;
    if (!(def->l0 > 0) || !isfinite(def->l0))
        return cs_error_set(err, CS_ERR_INVALID, "fairness: l0 = %g must be finite and > 0", def->l0), NULL;
    if (def->nfixed < 0 || (def->nfixed > 0 && !def->fixed))
        return cs_error_set(err, CS_ERR_INVALID, "fairness: nfixed %lld without a list", (long long)def->nfixed), NULL;
    cs_fairness *f = cs_calloc(1, sizeof *f);
    if (!f) return cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory"), NULL;
    f->nnodes = cs_design_nnodes(d), f->nseg = cs_design_nsegments(d), f->nq = cs_design_nvars(d);
    f->k = cs_design_control_points(d), f->np = f->nnodes + f->k * f->nseg, f->l0 = def->l0;
    f->seg_a = cs_malloc(sizeof(int64_t) * (size_t)f->nseg), f->seg_b = cs_malloc(sizeof(int64_t) * (size_t)f->nseg);
    f->in_start = cs_calloc((size_t)f->np + 1, sizeof(int64_t)), f->fixed = cs_calloc((size_t)f->np, sizeof(bool));
    f->ref = cs_calloc(2 * (size_t)f->np, sizeof(double));
    double *x = cs_malloc(sizeof(double) * 2 * (size_t)f->np);
    int64_t *fill = cs_malloc(sizeof(int64_t) * (size_t)f->np);
    cs_status st = f->seg_a && f->seg_b && f->in_start && f->fixed && f->ref && x && fill
                       ? CS_OK
                       : cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory");
    for (int64_t s = 0; s < f->nseg && st == CS_OK; ++s) cs_design_segment(d, s, NULL, &f->seg_a[s], &f->seg_b[s]);
    if (st == CS_OK) st = check_q(f, def->q_ref, "reference design q_ref", err);
    for (int64_t i = 0; i < def->nfixed && st == CS_OK; ++i)
        if (def->fixed[i] < 0 || def->fixed[i] >= f->np)
            st = cs_error_set(err, CS_ERR_INVALID, "fairness: fixed[%lld] = %lld not a point index in [0, %lld)",
                              (long long)i, (long long)def->fixed[i], (long long)f->np);
    if (st == CS_OK) {
        for (int64_t i = 0; i < def->nfixed; ++i) f->fixed[def->fixed[i]] = true;
        curve_edges(f, d, NULL);
        for (int64_t i = 0; i < f->np; ++i) f->fixed[i] = f->in_start[i + 1] == 0;
        for (int64_t i = 0; i < f->np; ++i) f->in_start[i + 1] += f->in_start[i];
        f->in_adj = cs_malloc(sizeof(int64_t) * (size_t)(f->in_start[f->np] > 0 ? f->in_start[f->np] : 1));
        if (!f->in_adj) st = cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory");
    }
    if (st == CS_OK) {
        memcpy(fill, f->in_start, sizeof(int64_t) * (size_t)f->np);
        curve_edges(f, d, fill);
    }
    if (st == CS_OK) {
        points(f, def->q_ref, x);
        for (int64_t i = 0; i < f->np; ++i)
            if (f->fixed[i]) f->ref[2 * i] = x[2 * i], f->ref[2 * i + 1] = x[2 * i + 1];
    }
    cs_free(x), cs_free(fill);
    if (st != CS_OK) cs_fairness_destroy(&f);
    return f;
}

cs_status cs_fairness_points(const cs_fairness *f, const double *q, double *xy, cs_error *err)
{
    if (!f || !xy) return cs_error_set(err, CS_ERR_INVALID, "fairness: NULL argument");
    cs_status st = check_q(f, q, "design variables", err);
    if (st == CS_OK) points(f, q, xy);
    return st;
}

cs_status cs_fairness_eval(const cs_fairness *f, const double *q, double *value, double *grad, cs_error *err)
{
    if (!f || !value) return cs_error_set(err, CS_ERR_INVALID, "fairness: NULL argument");
    cs_status st = check_q(f, q, "design variables", err);
    if (st != CS_OK) return st;
    double *x = cs_malloc(sizeof(double) * 4 * (size_t)f->np), *r = x ? x + 2 * f->np : NULL;
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory");
    points(f, q, x);
    laplacian(f, x, true, r);
    double s = 0;
    for (int64_t i = 0; i < 2 * f->np; ++i) s += r[i] * r[i];
    *value = 0.5 * s / (f->l0 * f->l0);
    if (grad) {
        laplacian_t(f, r, 1.0 / (f->l0 * f->l0), x);
        points_vjp(f, q, x, grad);
    }
    cs_free(x);
    return CS_OK;
}

cs_status cs_fairness_hvp(const cs_fairness *f, const double *q, const double *v, double *hv, cs_error *err)
{
    if (!f || !v || !hv) return cs_error_set(err, CS_ERR_INVALID, "fairness: NULL argument");
    cs_status st = check_q(f, q, "design variables", err);
    if (st != CS_OK) return st;
    if (!cs_all_finite(v, (size_t)f->nq)) return cs_error_set(err, CS_ERR_INVALID, "fairness: direction not finite");
    size_t m = 2 * (size_t)f->np;
    double *x = cs_malloc(sizeof(double) * 3 * m), *y = x ? x + m : NULL, *w = x ? x + 2 * m : NULL;
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory");
    double s = 1.0 / (f->l0 * f->l0);
    /* Gauss-Newton part J_xᵀ Lᵀ L J_x v / l0² */
    points_jvp(f, q, v, x);
    laplacian(f, x, false, y);
    laplacian_t(f, y, s, w);
    points_vjp(f, q, w, hv);
    /* curvature part with the point weights Lᵀ r / l0² */
    points(f, q, x);
    laplacian(f, x, true, y);
    laplacian_t(f, y, s, w);
    points_curvature(f, q, w, v, hv);
    cs_free(x);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* As a design term (cshell/design_opt.h): a function of q only. */

static cs_status term_eval(void *ctx, const double *q, const double *p, double *value, double *gq, double *gp,
                           cs_error *err)
{
    (void)p, (void)gp;
    const cs_fairness *f = ctx;
    if (!gq) return cs_fairness_eval(f, q, value, NULL, err);
    double *g = cs_malloc(sizeof(double) * (size_t)f->nq);
    if (!g) return cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory");
    cs_status st = cs_fairness_eval(f, q, value, g, err);
    for (int64_t i = 0; st == CS_OK && i < f->nq; ++i) gq[i] += g[i];
    cs_free(g);
    return st;
}

static cs_status term_hvp(void *ctx, const double *q, const double *p, const double *dq, const double *dp, double *hq,
                          double *hp, cs_error *err)
{
    (void)p, (void)dp, (void)hp;
    const cs_fairness *f = ctx;
    double *h = cs_malloc(sizeof(double) * (size_t)f->nq);
    if (!h) return cs_error_set(err, CS_ERR_NOMEM, "fairness: out of memory");
    cs_status st = cs_fairness_hvp(f, q, dq, h, err);
    for (int64_t i = 0; st == CS_OK && i < f->nq; ++i) hq[i] += h[i];
    cs_free(h);
    return st;
}

cs_design_term cs_fairness_design_term(cs_fairness *f, double weight)
{
    CS_ASSERT(f);
    cs_design_term t = {f, term_eval, weight, term_hvp};
    return t;
}
