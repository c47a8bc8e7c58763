/* cshell — C-shell designs: spline rods through planar joints, their constant-speed
 * reparameterization, sampled rest polylines, flat linkages and hand-written derivatives
 * (thesis §3.3, Appendix A.4; docs/equations.md "C-shell representation"; include/cshell/design.h). */
#include "cshell/design.h"

#include <assert.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "design/spline.h"

#define DESIGN_MAX_ITERATIONS 32

/* One spline of the refinement chain: points, knots, second derivatives, and the same-shaped
 * tangents (JVP) or adjoints (VJP). ival[p]: interval of this level used for point p of the
 * next level (or of the final samples for the last level). */
typedef struct level {
    int64_t n, stride; /* stride: index of original interpolation point i is i·stride */
    double *y, *u, *M, *dy, *du, *dM;
    int64_t *ival;
} level;

typedef struct curve {
    int64_t m, *nodes, seg0; /* nodes, first segment */
    bool closed;             /* periodic spline back to nodes[0] (one segment more) */
    int64_t nseg;            /* segments: m - 1, or m when closed */
    int64_t n0;              /* interpolation points nseg (k+1) + 1 (closed: the last is nodes[0] again) */
    level *lv;               /* refine_iterations + 1 levels */
} curve;

struct cs_design {
    int64_t nnodes, ncurves, nseg, k, N, np, r, iters, njoints, maxn;
    curve *curves;
    int64_t *node_joint, *seg_curve, *seg_a, *seg_b;
    double *work;    /* 3 maxn */
    double *scratch; /* nsamples: samples of the forward pass behind the derivatives */
};

cs_design_def cs_design_def_default(void)
{
    cs_design_def d;
    memset(&d, 0, sizeof d);
    d.control_points = 1, d.edges_per_segment = 10, d.oversample = 1;
    d.refine_samples = 16, d.refine_iterations = 2;
    return d;
}

void cs_design_destroy(cs_design **dp)
{
    if (!dp || !*dp) return;
    cs_design *d = *dp;
    if (d->curves)
        for (int64_t c = 0; c < d->ncurves; ++c) {
            curve *cv = &d->curves[c];
            cs_free(cv->nodes);
            if (cv->lv)
                for (int64_t l = 0; l <= d->iters; ++l) {
                    level *L = &cv->lv[l];
                    cs_free(L->y), cs_free(L->u), cs_free(L->M), cs_free(L->dy), cs_free(L->du), cs_free(L->dM), cs_free(L->ival);
                }
            cs_free(cv->lv);
        }
    cs_free(d->curves), cs_free(d->node_joint), cs_free(d->seg_curve), cs_free(d->seg_a), cs_free(d->seg_b), cs_free(d->work), cs_free(d->scratch);
    cs_free(d);
    *dp = NULL;
}

static cs_status check_def(const cs_design_def *def, cs_error *err)
{
    if (!def) return cs_error_set(err, CS_ERR_INVALID, "design: NULL definition");
    if (def->nnodes < 1) return cs_error_set(err, CS_ERR_INVALID, "design: needs at least one node");
    if (def->ncurves < 1 || !def->curves) return cs_error_set(err, CS_ERR_INVALID, "design: needs at least one curve");
    if (def->control_points < 0)
        return cs_error_set(err, CS_ERR_INVALID, "design: control_points %lld < 0", (long long)def->control_points);
    if (def->edges_per_segment < 5)
        return cs_error_set(err, CS_ERR_INVALID, "design: edges_per_segment %lld < 5", (long long)def->edges_per_segment);
    if (def->oversample < 1)
        return cs_error_set(err, CS_ERR_INVALID, "design: oversample %lld < 1", (long long)def->oversample);
    if (def->refine_samples < 1)
        return cs_error_set(err, CS_ERR_INVALID, "design: refine_samples %lld < 1", (long long)def->refine_samples);
    if (def->refine_iterations < 0 || def->refine_iterations > DESIGN_MAX_ITERATIONS)
        return cs_error_set(err, CS_ERR_INVALID, "design: refine_iterations %lld not in [0, %d]",
                            (long long)def->refine_iterations, DESIGN_MAX_ITERATIONS);
    int64_t *refs = cs_calloc((size_t)def->nnodes, sizeof *refs);
    if (!refs) return cs_error_set(err, CS_ERR_NOMEM, "design: out of memory");
    cs_status st = CS_OK;
    for (int64_t c = 0; c < def->ncurves && st == CS_OK; ++c) {
        const cs_design_curve *cv = &def->curves[c];
        if (cv->nnodes < (cv->closed ? 3 : 2) || !cv->nodes) {
            st = cs_error_set(err, CS_ERR_INVALID, "design: %scurve %lld has %lld nodes (needs at least %d)",
                              cv->closed ? "closed " : "", (long long)c, (long long)cv->nnodes, cv->closed ? 3 : 2);
            break;
        }
        for (int64_t i = 0; i < cv->nnodes && st == CS_OK; ++i) {
            int64_t j = cv->nodes[i];
            if (j < 0 || j >= def->nnodes) {
                st = cs_error_set(err, CS_ERR_INVALID, "design: curve %lld node %lld: index %lld out of range",
                                  (long long)c, (long long)i, (long long)j);
                break;
            }
            for (int64_t i2 = 0; i2 < i; ++i2)
                if (cv->nodes[i2] == j)
                    st = cs_error_set(err, CS_ERR_INVALID, "design: curve %lld passes node %lld twice", (long long)c,
                                      (long long)j);
            if (++refs[j] > 2)
                st = cs_error_set(err, CS_ERR_INVALID, "design: node %lld lies on more than two curves", (long long)j);
        }
    }
    for (int64_t j = 0; j < def->nnodes && st == CS_OK; ++j)
        if (refs[j] == 0) st = cs_error_set(err, CS_ERR_INVALID, "design: node %lld lies on no curve", (long long)j);
    for (int64_t c = 0; c < def->ncurves && st == CS_OK; ++c) {
        const cs_design_curve *cv = &def->curves[c];
        /* a closed curve has no ends: every node on it is a joint */
        for (int64_t i = cv->closed ? 0 : 1; i + (cv->closed ? 0 : 1) < cv->nnodes; ++i)
            if (refs[cv->nodes[i]] == 1) {
                st = cs_error_set(err, CS_ERR_INVALID,
                                  "design: node %lld %s curve %lld crosses no other curve (not a joint)",
                                  (long long)cv->nodes[i], cv->closed ? "on closed" : "inside", (long long)c);
                break;
            }
    }
    cs_free(refs);
    return st;
}

static bool alloc_level(level *L, int64_t n, int64_t nnext)
{
    L->n = n;
    L->y = cs_malloc(sizeof(double) * 2 * (size_t)n), L->dy = cs_malloc(sizeof(double) * 2 * (size_t)n);
    L->M = cs_malloc(sizeof(double) * 2 * (size_t)n), L->dM = cs_malloc(sizeof(double) * 2 * (size_t)n);
    L->u = cs_malloc(sizeof(double) * (size_t)n), L->du = cs_malloc(sizeof(double) * (size_t)n);
    L->ival = cs_malloc(sizeof(int64_t) * (size_t)nnext);
    return L->y && L->dy && L->M && L->dM && L->u && L->du && L->ival;
}

cs_design *cs_design_create(const cs_design_def *def, cs_error *err)
{
    if (check_def(def, err) != CS_OK) return NULL;
    cs_design *d = cs_calloc(1, sizeof *d);
    if (!d) return cs_error_set(err, CS_ERR_NOMEM, "design: out of memory"), NULL;
    d->nnodes = def->nnodes, d->ncurves = def->ncurves, d->k = def->control_points;
    d->N = def->edges_per_segment, d->np = def->edges_per_segment * def->oversample + 1;
    d->r = def->refine_samples, d->iters = def->refine_iterations;
    for (int64_t c = 0; c < d->ncurves; ++c) d->nseg += cs_design_curve_nsegments(&def->curves[c]);
    d->curves = cs_calloc((size_t)d->ncurves, sizeof *d->curves);
    d->node_joint = cs_malloc(sizeof(int64_t) * (size_t)d->nnodes);
    d->seg_curve = cs_malloc(sizeof(int64_t) * (size_t)d->nseg);
    d->seg_a = cs_malloc(sizeof(int64_t) * (size_t)d->nseg), d->seg_b = cs_malloc(sizeof(int64_t) * (size_t)d->nseg);
    bool ok = d->curves && d->node_joint && d->seg_curve && d->seg_a && d->seg_b;
    int64_t s = 0;
    for (int64_t c = 0; c < d->ncurves && ok; ++c) {
        curve *cv = &d->curves[c];
        cv->m = def->curves[c].nnodes, cv->seg0 = s;
        cv->closed = def->curves[c].closed, cv->nseg = cs_design_curve_nsegments(&def->curves[c]);
        cv->nodes = cs_malloc(sizeof(int64_t) * (size_t)cv->m);
        cv->lv = cs_calloc((size_t)d->iters + 1, sizeof *cv->lv);
        if (!cv->nodes || !cv->lv) {
            ok = false;
            break;
        }
        memcpy(cv->nodes, def->curves[c].nodes, sizeof(int64_t) * (size_t)cv->m);
        for (int64_t i = 0; i < cv->nseg; ++i, ++s)
            d->seg_curve[s] = c, d->seg_a[s] = cv->nodes[i], d->seg_b[s] = cv->nodes[(i + 1) % cv->m];
        cv->n0 = cv->nseg * (d->k + 1) + 1;
        int64_t nref = (cv->n0 - 1) * d->r + 1;
        for (int64_t l = 0; l <= d->iters && ok; ++l) {
            int64_t n = l == 0 ? cv->n0 : nref, nnext = l == d->iters ? cv->nseg * d->np : nref;
            ok = alloc_level(&cv->lv[l], n, nnext);
            cv->lv[l].stride = l == 0 ? 1 : d->r;
            if (n > d->maxn) d->maxn = n;
        }
    }
    if (ok) ok = (d->work = cs_malloc(sizeof(double) * 4 * (size_t)d->maxn)) != NULL;
    if (ok) ok = (d->scratch = cs_malloc(sizeof(double) * (size_t)cs_design_nsamples(d))) != NULL;
    if (!ok) {
        cs_design_destroy(&d);
        return cs_error_set(err, CS_ERR_NOMEM, "design: out of memory"), NULL;
    }
    /* joints: nodes on two curves, numbered in node order */
    for (int64_t j = 0; j < d->nnodes; ++j) d->node_joint[j] = 0;
    for (int64_t c = 0; c < d->ncurves; ++c)
        for (int64_t i = 0; i < d->curves[c].m; ++i) ++d->node_joint[d->curves[c].nodes[i]];
    for (int64_t j = 0; j < d->nnodes; ++j) d->node_joint[j] = d->node_joint[j] == 2 ? d->njoints++ : -1;
    return d;
}

int64_t cs_design_nvars(const cs_design *d) { return 2 * d->nnodes + d->k * d->nseg; }
int64_t cs_design_nnodes(const cs_design *d) { return d->nnodes; }
int64_t cs_design_ncurves(const cs_design *d) { return d->ncurves; }
int64_t cs_design_nsegments(const cs_design *d) { return d->nseg; }
int64_t cs_design_njoints(const cs_design *d) { return d->njoints; }
int64_t cs_design_segment_npoints(const cs_design *d) { return d->np; }
int64_t cs_design_nsamples(const cs_design *d) { return 2 * d->np * d->nseg; }
int64_t cs_design_edges_per_segment(const cs_design *d) { return d->N; }
int64_t cs_design_control_points(const cs_design *d) { return d->k; }
int64_t cs_design_curve_nsegments(const cs_design_curve *c) { return c->closed ? c->nnodes : c->nnodes - 1; }
bool cs_design_curve_closed(const cs_design *d, int64_t curve)
{
    assert(curve >= 0 && curve < d->ncurves);
    return d->curves[curve].closed;
}
int64_t cs_design_node_joint(const cs_design *d, int64_t node)
{
    assert(node >= 0 && node < d->nnodes);
    return d->node_joint[node];
}
int64_t cs_design_offset_index(const cs_design *d, int64_t seg)
{
    assert(seg >= 0 && seg < d->nseg);
    return 2 * d->nnodes + d->k * seg;
}
void cs_design_segment(const cs_design *d, int64_t seg, int64_t *curve_, int64_t *node_start, int64_t *node_end)
{
    assert(seg >= 0 && seg < d->nseg);
    if (curve_) *curve_ = d->seg_curve[seg];
    if (node_start) *node_start = d->seg_a[seg];
    if (node_end) *node_end = d->seg_b[seg];
}

/* ---------------------------------------------------------------------------------- */
/* Stage 0: interpolation points of a curve from q (joints and control points, §3.3). */

/* Chord of segment a → b: unit direction e, left normal n = ẑ × e, length. */
static double chord_frame(const double *q, int64_t a, int64_t b, double e[2], double n[2])
{
    e[0] = q[2 * b] - q[2 * a], e[1] = q[2 * b + 1] - q[2 * a + 1];
    double l = hypot(e[0], e[1]);
    e[0] /= l, e[1] /= l;
    n[0] = -e[1], n[1] = e[0];
    return l;
}

static void stage0(const cs_design *d, const curve *cv, const double *q, double *X)
{
    int64_t k = d->k;
    for (int64_t i = 0; i < cv->nseg; ++i) {
        int64_t a = cv->nodes[i], b = cv->nodes[(i + 1) % cv->m];
        const double *off = q + cs_design_offset_index(d, cv->seg0 + i);
        double e[2], n[2], l = chord_frame(q, a, b, e, n);
        double *x = X + 2 * i * (k + 1);
        x[0] = q[2 * a], x[1] = q[2 * a + 1];
        for (int64_t j = 1; j <= k; ++j) {
            double f = (double)j / (double)(k + 1);
            for (int c = 0; c < 2; ++c) x[2 * j + c] = q[2 * a + c] + f * l * e[c] + off[j - 1] * n[c];
        }
    }
    int64_t last = cv->nodes[cv->closed ? 0 : cv->m - 1];
    X[2 * (cv->n0 - 1)] = q[2 * last], X[2 * (cv->n0 - 1) + 1] = q[2 * last + 1];
}

/* dx_j = dc_a + f dd + dc⊥ n + c⊥ dn, dn = (J dd - n (e·dd)) / l, J = rotation by +90°. */
static void stage0_jvp(const cs_design *d, const curve *cv, const double *q, const double *dq, double *dX)
{
    int64_t k = d->k;
    for (int64_t i = 0; i < cv->nseg; ++i) {
        int64_t a = cv->nodes[i], b = cv->nodes[(i + 1) % cv->m], io = cs_design_offset_index(d, cv->seg0 + i);
        double e[2], n[2], l = chord_frame(q, a, b, e, n);
        double dd[2] = {dq[2 * b] - dq[2 * a], dq[2 * b + 1] - dq[2 * a + 1]};
        double ed = e[0] * dd[0] + e[1] * dd[1];
        double dn[2] = {(-dd[1] - n[0] * ed) / l, (dd[0] - n[1] * ed) / l};
        double *x = dX + 2 * i * (k + 1);
        x[0] = dq[2 * a], x[1] = dq[2 * a + 1];
        for (int64_t j = 1; j <= k; ++j) {
            double f = (double)j / (double)(k + 1);
            for (int c = 0; c < 2; ++c)
                x[2 * j + c] = dq[2 * a + c] + f * dd[c] + dq[io + j - 1] * n[c] + q[io + j - 1] * dn[c];
        }
    }
    int64_t last = cv->nodes[cv->closed ? 0 : cv->m - 1];
    dX[2 * (cv->n0 - 1)] = dq[2 * last], dX[2 * (cv->n0 - 1) + 1] = dq[2 * last + 1];
}

static void stage0_vjp(const cs_design *d, const curve *cv, const double *q, const double *Xbar, double *gq)
{
    int64_t k = d->k;
    for (int64_t i = 0; i < cv->nseg; ++i) {
        int64_t a = cv->nodes[i], b = cv->nodes[(i + 1) % cv->m], io = cs_design_offset_index(d, cv->seg0 + i);
        double e[2], n[2], l = chord_frame(q, a, b, e, n);
        const double *x = Xbar + 2 * i * (k + 1);
        double dbar[2] = {0, 0}, nbar[2] = {0, 0};
        gq[2 * a] += x[0], gq[2 * a + 1] += x[1];
        for (int64_t j = 1; j <= k; ++j) {
            double f = (double)j / (double)(k + 1);
            const double *xb = x + 2 * j;
            gq[2 * a] += xb[0], gq[2 * a + 1] += xb[1];
            dbar[0] += f * xb[0], dbar[1] += f * xb[1];
            gq[io + j - 1] += xb[0] * n[0] + xb[1] * n[1];
            nbar[0] += q[io + j - 1] * xb[0], nbar[1] += q[io + j - 1] * xb[1];
        }
        /* dbar += (Jᵀ nbar - e (n·nbar)) / l, Jᵀ (x, y) = (y, -x) */
        double nn = n[0] * nbar[0] + n[1] * nbar[1];
        dbar[0] += (nbar[1] - e[0] * nn) / l, dbar[1] += (-nbar[0] - e[1] * nn) / l;
        gq[2 * b] += dbar[0], gq[2 * b + 1] += dbar[1];
        gq[2 * a] -= dbar[0], gq[2 * a + 1] -= dbar[1];
    }
    int64_t last = cv->nodes[cv->closed ? 0 : cv->m - 1];
    gq[2 * last] += Xbar[2 * (cv->n0 - 1)], gq[2 * last + 1] += Xbar[2 * (cv->n0 - 1) + 1];
}

/* ---------------------------------------------------------------------------------- */
/* Sampling a level: refinement points of the next level (Appendix A.4) or the final segment
 * polylines. Both take, for every original interval or segment [ia, ib] of the level, points
 * at t = u_ia + λ (u_ib - u_ia) for evenly spaced λ; the two ends are copies of the level's
 * points (so joints and control points are kept exactly). */

typedef struct span_sampler {
    int64_t nspans, per; /* spans, points per span (excluding the shared end) */
    int64_t span_len;    /* indices of the level per span */
} span_sampler;

static span_sampler refine_sampler(const cs_design *d, const curve *cv, const level *L)
{
    span_sampler s = {cv->n0 - 1, d->r, L->stride};
    return s;
}

static span_sampler final_sampler(const cs_design *d, const curve *cv, const level *L)
{
    span_sampler s = {cv->nseg, d->np - 1, L->stride * (d->k + 1)};
    return s;
}

/* Output index of point j of span i: refinement levels share span ends, the final samples
 * store np points per segment. */
static int64_t out_index(const span_sampler *s, bool shared, int64_t i, int64_t j)
{
    return shared ? i * s->per + j : i * (s->per + 1) + j;
}

static void sample_level(level *L, const span_sampler *s, bool shared, double *out)
{
    for (int64_t i = 0; i < s->nspans; ++i) {
        int64_t ia = i * s->span_len, ib = ia + s->span_len;
        int64_t jmax = shared && i + 1 < s->nspans ? s->per - 1 : s->per;
        for (int64_t j = 0; j <= jmax; ++j) {
            int64_t o = out_index(s, shared, i, j);
            double *p = out + 2 * o;
            if (j == 0 || j == s->per) {
                int64_t src = j == 0 ? ia : ib;
                p[0] = L->y[2 * src], p[1] = L->y[2 * src + 1];
                L->ival[o] = -1;
                continue;
            }
            double lam = (double)j / (double)s->per, t = L->u[ia] + lam * (L->u[ib] - L->u[ia]);
            int64_t iv = ia + csi_spline_interval(ib - ia + 1, L->u + ia, t);
            L->ival[o] = iv;
            csi_spline_eval_on(L->u, L->y, L->M, iv, t, p, NULL, NULL);
        }
    }
}

static void sample_level_jvp(const level *L, const span_sampler *s, bool shared, double *dout)
{
    for (int64_t i = 0; i < s->nspans; ++i) {
        int64_t ia = i * s->span_len, ib = ia + s->span_len;
        int64_t jmax = shared && i + 1 < s->nspans ? s->per - 1 : s->per;
        for (int64_t j = 0; j <= jmax; ++j) {
            int64_t o = out_index(s, shared, i, j);
            double *p = dout + 2 * o;
            if (j == 0 || j == s->per) {
                int64_t src = j == 0 ? ia : ib;
                p[0] = L->dy[2 * src], p[1] = L->dy[2 * src + 1];
                continue;
            }
            double lam = (double)j / (double)s->per, t = L->u[ia] + lam * (L->u[ib] - L->u[ia]);
            double dt = L->du[ia] + lam * (L->du[ib] - L->du[ia]);
            csi_spline_eval_jvp(L->u, L->y, L->M, L->ival[o], t, dt, L->du, L->dy, L->dM, p);
        }
    }
}

/* Adjoints of the level (L->dy, du, dM) += from the output adjoints wout. */
static void sample_level_vjp(level *L, const span_sampler *s, bool shared, const double *wout)
{
    for (int64_t i = 0; i < s->nspans; ++i) {
        int64_t ia = i * s->span_len, ib = ia + s->span_len;
        int64_t jmax = shared && i + 1 < s->nspans ? s->per - 1 : s->per;
        for (int64_t j = 0; j <= jmax; ++j) {
            int64_t o = out_index(s, shared, i, j);
            const double *w = wout + 2 * o;
            if (j == 0 || j == s->per) {
                int64_t src = j == 0 ? ia : ib;
                L->dy[2 * src] += w[0], L->dy[2 * src + 1] += w[1];
                continue;
            }
            double lam = (double)j / (double)s->per, t = L->u[ia] + lam * (L->u[ib] - L->u[ia]), tbar = 0;
            csi_spline_eval_vjp(L->u, L->y, L->M, L->ival[o], t, w, &tbar, L->du, L->dy, L->dM);
            L->du[ia] += (1 - lam) * tbar, L->du[ib] += lam * tbar;
        }
    }
}

/* ---------------------------------------------------------------------------------- */
/* Whole curves */

static cs_status check_q(const cs_design *d, const double *q, cs_error *err)
{
    if (!q) return cs_error_set(err, CS_ERR_INVALID, "design: NULL variables");
    if (!cs_all_finite(q, (size_t)cs_design_nvars(d)))
        return cs_error_set(err, CS_ERR_INVALID, "design: variables are not finite (NaN or Inf)");
    for (int64_t s = 0; s < d->nseg; ++s) {
        int64_t a = d->seg_a[s], b = d->seg_b[s];
        if (!(hypot(q[2 * b] - q[2 * a], q[2 * b + 1] - q[2 * a + 1]) > 0))
            return cs_error_set(err, CS_ERR_INVALID, "design: curve %lld: nodes %lld and %lld coincide",
                                (long long)d->seg_curve[s], (long long)a, (long long)b);
    }
    return CS_OK;
}

/* Forward pass of curve c: all levels (the tape) and its segments' samples into P. */
static cs_status curve_forward(cs_design *d, int64_t c, const double *q, double *P, cs_error *err)
{
    curve *cv = &d->curves[c];
    stage0(d, cv, q, cv->lv[0].y);
    for (int64_t l = 0; l <= d->iters; ++l) {
        level *L = &cv->lv[l];
        if (!csi_spline_chord_knots(L->n, L->y, L->u) || !csi_spline_fit(L->n, cv->closed, L->u, L->y, L->M, d->work))
            return cs_error_set(err, CS_ERR_INVALID,
                                "design: curve %lld: degenerate spline at refinement %lld (coincident "
                                "interpolation points: offsets too large?)",
                                (long long)c, (long long)l);
        if (l < d->iters) {
            span_sampler s = refine_sampler(d, cv, L);
            sample_level(L, &s, true, cv->lv[l + 1].y);
        }
    }
    level *L = &cv->lv[d->iters];
    span_sampler s = final_sampler(d, cv, L);
    sample_level(L, &s, false, P + 2 * d->np * cv->seg0);
    return CS_OK;
}

static void curve_jvp(cs_design *d, int64_t c, const double *q, const double *dq, double *dP)
{
    curve *cv = &d->curves[c];
    stage0_jvp(d, cv, q, dq, cv->lv[0].dy);
    for (int64_t l = 0; l <= d->iters; ++l) {
        level *L = &cv->lv[l];
        csi_spline_chord_knots_jvp(L->n, L->y, L->dy, L->du);
        csi_spline_fit_jvp(L->n, cv->closed, L->u, L->y, L->M, L->du, L->dy, L->dM, d->work);
        if (l < d->iters) {
            span_sampler s = refine_sampler(d, cv, L);
            sample_level_jvp(L, &s, true, cv->lv[l + 1].dy);
        }
    }
    level *L = &cv->lv[d->iters];
    span_sampler s = final_sampler(d, cv, L);
    sample_level_jvp(L, &s, false, dP + 2 * d->np * cv->seg0);
}

/* Reverse pass: the adjoint of every stage in reverse order; gq += (∂P_c/∂q)ᵀ w. */
static void curve_vjp(cs_design *d, int64_t c, const double *q, const double *w, double *gq)
{
    curve *cv = &d->curves[c];
    for (int64_t l = 0; l <= d->iters; ++l) {
        level *L = &cv->lv[l];
        memset(L->dy, 0, sizeof(double) * 2 * (size_t)L->n), memset(L->dM, 0, sizeof(double) * 2 * (size_t)L->n);
        memset(L->du, 0, sizeof(double) * (size_t)L->n);
    }
    level *L = &cv->lv[d->iters];
    span_sampler s = final_sampler(d, cv, L);
    sample_level_vjp(L, &s, false, w + 2 * d->np * cv->seg0);
    for (int64_t l = d->iters; l >= 0; --l) {
        L = &cv->lv[l];
        csi_spline_fit_vjp(L->n, cv->closed, L->u, L->y, L->M, L->dM, L->du, L->dy, d->work);
        csi_spline_chord_knots_vjp(L->n, L->y, L->du, L->dy);
        if (l > 0) {
            level *prev = &cv->lv[l - 1];
            span_sampler sp = refine_sampler(d, cv, prev);
            sample_level_vjp(prev, &sp, true, L->dy);
        }
    }
    stage0_vjp(d, cv, q, cv->lv[0].dy, gq);
}

/* max |‖S'‖ / mean - 1| of the final spline of curve c (16 samples per knot interval). */
static double curve_speed_dev(const cs_design *d, int64_t c)
{
    const level *L = &d->curves[c].lv[d->iters];
    int64_t T = 16 * (L->n - 1);
    double mean = 0, lo = INFINITY, hi = 0;
    for (int64_t j = 0; j <= T; ++j) {
        double t = (double)j / (double)T, S1[2];
        csi_spline_eval(L->n, L->u, L->y, L->M, t, NULL, S1, NULL);
        double v = hypot(S1[0], S1[1]);
        mean += (j == 0 || j == T ? 0.5 : 1.0) * v / (double)T;
        lo = fmin(lo, v), hi = fmax(hi, v);
    }
    return fmax(hi / mean - 1, 1 - lo / mean);
}

cs_status cs_design_sample(cs_design *d, const double *q, double *P, double *speed_dev, cs_error *err)
{
    if (!d || !P) return cs_error_set(err, CS_ERR_INVALID, "design: NULL argument");
    cs_status st = check_q(d, q, err);
    double dev = 0;
    for (int64_t c = 0; c < d->ncurves && st == CS_OK; ++c) {
        st = curve_forward(d, c, q, P, err);
        if (st == CS_OK && speed_dev) dev = fmax(dev, curve_speed_dev(d, c));
    }
    if (speed_dev) *speed_dev = dev;
    return st;
}

/* Forward pass only (the tape), for the derivatives; the samples go to the scratch buffer. */
static cs_status forward_all(cs_design *d, const double *q, cs_error *err)
{
    return cs_design_sample(d, q, d->scratch, NULL, err);
}

cs_status cs_design_jvp(cs_design *d, const double *q, const double *dq, double *dP, cs_error *err)
{
    if (!d || !dq || !dP) return cs_error_set(err, CS_ERR_INVALID, "design: NULL argument");
    if (!cs_all_finite(dq, (size_t)cs_design_nvars(d)))
        return cs_error_set(err, CS_ERR_INVALID, "design: direction is not finite");
    cs_status st = forward_all(d, q, err);
    if (st != CS_OK) return st;
    for (int64_t c = 0; c < d->ncurves; ++c) curve_jvp(d, c, q, dq, dP);
    return CS_OK;
}

cs_status cs_design_vjp(cs_design *d, const double *q, const double *w, double *gq, cs_error *err)
{
    if (!d || !w || !gq) return cs_error_set(err, CS_ERR_INVALID, "design: NULL argument");
    if (!cs_all_finite(w, (size_t)cs_design_nsamples(d)))
        return cs_error_set(err, CS_ERR_INVALID, "design: adjoint vector is not finite");
    cs_status st = forward_all(d, q, err);
    if (st != CS_OK) return st;
    memset(gq, 0, sizeof(double) * (size_t)cs_design_nvars(d));
    for (int64_t c = 0; c < d->ncurves; ++c) curve_vjp(d, c, q, w, gq);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* The flat linkage */

void cs_design_linkage_free(cs_design_linkage *out)
{
    if (!out) return;
    cs_free(out->joint_positions), cs_free(out->segments), cs_free(out->points);
    memset(out, 0, sizeof *out);
}

cs_status cs_design_to_linkage_def(cs_design *d, const double *q, const cs_rod_edge_props *props,
                                   cs_design_linkage *out, cs_error *err)
{
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "design: NULL output");
    memset(out, 0, sizeof *out);
    if (!d || !props) return cs_error_set(err, CS_ERR_INVALID, "design: NULL argument");
    if (!(props->EA > 0) || !cs_all_finite(props->B, 3) || !isfinite(props->GJ) || !isfinite(props->rhoA) ||
        !isfinite(props->EA))
        return cs_error_set(err, CS_ERR_INVALID, "design: edge properties must be finite with EA > 0");
    int64_t ns = d->nseg, np = d->np;
    double *P = d->scratch;
    out->joint_positions = cs_calloc(3 * (size_t)(d->njoints > 0 ? d->njoints : 1), sizeof(double));
    out->segments = cs_malloc(sizeof *out->segments * (size_t)ns);
    out->points = cs_malloc(sizeof(double) * 3 * (size_t)(np * ns));
    if (!out->joint_positions || !out->segments || !out->points) {
        cs_design_linkage_free(out);
        return cs_error_set(err, CS_ERR_NOMEM, "design: out of memory");
    }
    cs_status st = cs_design_sample(d, q, P, NULL, err);
    if (st != CS_OK) {
        cs_design_linkage_free(out);
        return st;
    }
    for (int64_t j = 0; j < d->nnodes; ++j)
        if (d->node_joint[j] >= 0) {
            double *p = out->joint_positions + 3 * d->node_joint[j];
            p[0] = q[2 * j], p[1] = q[2 * j + 1], p[2] = 0;
        }
    for (int64_t k = 0; k < np * ns; ++k)
        out->points[3 * k] = P[2 * k], out->points[3 * k + 1] = P[2 * k + 1], out->points[3 * k + 2] = 0;
    for (int64_t s = 0; s < ns; ++s) {
        cs_linkage_segment_def sd = cs_linkage_segment_def_default();
        int64_t a = d->seg_a[s], b = d->seg_b[s];
        sd.joint_start = d->node_joint[a], sd.joint_end = d->node_joint[b];
        sd.free_start[0] = q[2 * a], sd.free_start[1] = q[2 * a + 1], sd.free_start[2] = 0;
        sd.free_end[0] = q[2 * b], sd.free_end[1] = q[2 * b + 1], sd.free_end[2] = 0;
        sd.npoints = np, sd.points = out->points + 3 * np * s;
        sd.props = *props, sd.rod = d->seg_curve[s];
        out->segments[s] = sd;
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = d->njoints, def.joint_positions = out->joint_positions;
    def.nsegments = ns, def.segments = out->segments, def.edges_per_segment = d->N;
    out->def = def;
    return CS_OK;
}
