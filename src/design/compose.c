/* cshell — edits of the annulus in its polar rectangle before mapping to the plane (thesis
 * §4.6, Figure 4.5) and composition of two layouts by cutting and reconnecting their boundary
 * curves (thesis §3.6, Figure 3.3). See include/cshell/design_family.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "design/planar_map.h"

/* ---------------------------------------------------------------------------------- */
/* Polar rectangle */

/* a wrapped to [-π, π) */
static double wrap_pi(double a)
{
    double w = fmod(a + CS_PI, 2 * CS_PI);
    if (w < 0) w += 2 * CS_PI;
    return w - CS_PI;
}

static void polar_map1(int64_t ne, const cs_polar_edit *E, double p[2])
{
    for (int64_t e = 0; e < ne; ++e) {
        const cs_polar_edit *x = E + e;
        switch (x->kind) {
        case CS_POLAR_RBF: {
            double dt0 = wrap_pi(p[0] - x->theta), dr = p[1] - x->rho, g0 = 0, g1 = 0;
            for (int j = -2; j <= 2; ++j) {
                double dt = dt0 + 2 * CS_PI * j, d = hypot(dt, dr);
                if (d > 0) {
                    double w = x->strength * exp(-d * d / (x->extent * x->extent)) / d;
                    g0 += w * dt, g1 += w * dr;
                }
            }
            p[0] += g0, p[1] += g1;
            break;
        }
        case CS_POLAR_PROFILE: p[1] = copysign(pow(fabs(p[1]), x->power), p[1]); break;
        case CS_POLAR_TWIST: p[0] += x->tau * p[1]; break;
        }
    }
}

void cs_polar_map(int64_t nedits, const cs_polar_edit *edits, int64_t n, const double *in, double *out)
{
    for (int64_t i = 0; i < n; ++i) {
        double p[2] = {in[2 * i], in[2 * i + 1]};
        polar_map1(nedits, edits, p);
        out[2 * i] = p[0], out[2 * i + 1] = p[1];
    }
}

/* det of the Jacobian of the rectangle map at p (central differences) */
static double polar_det(int64_t ne, const cs_polar_edit *E, const double p[2])
{
    const double h = 1e-6;
    double a[2] = {p[0] + h, p[1]}, b[2] = {p[0] - h, p[1]}, c[2] = {p[0], p[1] + h}, d[2] = {p[0], p[1] - h};
    polar_map1(ne, E, a), polar_map1(ne, E, b), polar_map1(ne, E, c), polar_map1(ne, E, d);
    double j00 = (a[0] - b[0]) / (2 * h), j10 = (a[1] - b[1]) / (2 * h);
    double j01 = (c[0] - d[0]) / (2 * h), j11 = (c[1] - d[1]) / (2 * h);
    return j00 * j11 - j01 * j10;
}

typedef struct polar_ctx {
    int64_t ne;
    const cs_polar_edit *E;
    double r0, dr; /* r = r0 + dr ρ */
} polar_ctx;

/* plane image of rectangle point p; false when r <= 0 or a fold */
static bool polar_to_plane(const polar_ctx *c, const double p_in[2], double xy[2])
{
    double p[2] = {p_in[0], p_in[1]};
    if (!(polar_det(c->ne, c->E, p_in) > 0)) return false;
    polar_map1(c->ne, c->E, p);
    double r = c->r0 + c->dr * p[1];
    if (!(r > 0) || !isfinite(p[0])) return false;
    xy[0] = r * cos(p[0]), xy[1] = r * sin(p[0]);
    return true;
}

enum { POLAR_SAMPLES = 65 };

cs_status cs_layout_annulus_polar(const cs_annulus_def *def, int64_t nedits, const cs_polar_edit *edits,
                                  cs_layout *out, cs_error *err)
{
    if (!def || !out || nedits < 0 || (nedits > 0 && !edits))
        return cs_error_set(err, CS_ERR_INVALID, "polar annulus: NULL argument");
    memset(out, 0, sizeof *out);
    for (int64_t e = 0; e < nedits; ++e) {
        const cs_polar_edit *x = edits + e;
        double v[6] = {x->theta, x->rho, x->strength, x->extent, x->power, x->tau};
        if (x->kind == CS_POLAR_RBF && (!cs_all_finite(v, 4) || !(x->extent > 0)))
            return cs_error_set(err, CS_ERR_INVALID, "polar annulus: edit %lld: RBF point must be finite with extent > 0",
                                (long long)e);
        if (x->kind == CS_POLAR_PROFILE && !(isfinite(x->power) && x->power > 0))
            return cs_error_set(err, CS_ERR_INVALID, "polar annulus: edit %lld: profile power must be finite and > 0",
                                (long long)e);
        if (x->kind == CS_POLAR_TWIST && !isfinite(x->tau))
            return cs_error_set(err, CS_ERR_INVALID, "polar annulus: edit %lld: twist must be finite", (long long)e);
        if (x->kind != CS_POLAR_RBF && x->kind != CS_POLAR_PROFILE && x->kind != CS_POLAR_TWIST)
            return cs_error_set(err, CS_ERR_INVALID, "polar annulus: edit %lld: unknown kind %d", (long long)e, (int)x->kind);
    }
    cs_layout L;
    cs_status st = cs_layout_annulus(def, &L, err);
    if (st != CS_OK) return st;
    polar_ctx c = {nedits, edits, def->r_inner, def->r_outer - def->r_inner};
    /* rectangle coordinates of the nodes (the plain annulus: r linear in ρ) */
    double *tr = cs_malloc(sizeof(double) * 2 * (size_t)L.nnodes), *pts = cs_malloc(sizeof(double) * 2 * POLAR_SAMPLES);
    if (!tr || !pts) {
        cs_free(tr), cs_free(pts), cs_layout_free(&L);
        return cs_error_set(err, CS_ERR_NOMEM, "polar annulus: out of memory");
    }
    for (int64_t v = 0; v < L.nnodes; ++v) {
        const double *x = L.xy + 2 * v;
        tr[2 * v] = atan2(x[1], x[0]), tr[2 * v + 1] = (hypot(x[0], x[1]) - c.r0) / c.dr;
    }
    const int64_t k = L.control_points;
    for (int64_t cu = 0; cu < L.ncurves && st == CS_OK; ++cu)
        for (int64_t i = L.curve_start[cu]; i + 1 < L.curve_start[cu + 1] && st == CS_OK; ++i) {
            const double *a = tr + 2 * L.curve_nodes[i], *b = tr + 2 * L.curve_nodes[i + 1];
            double dt = wrap_pi(b[0] - a[0]), drho = b[1] - a[1];
            for (int j = 0; j < POLAR_SAMPLES && st == CS_OK; ++j) {
                double t = (double)j / (POLAR_SAMPLES - 1);
                double p[2] = {j == 0 ? a[0] : a[0] + t * dt, j == POLAR_SAMPLES - 1 ? b[1] : a[1] + t * drho};
                if (j == POLAR_SAMPLES - 1) p[0] = a[0] + dt;
                if (!polar_to_plane(&c, p, pts + 2 * j))
                    st = cs_error_set(err, CS_ERR_INVALID,
                                      "polar annulus: the edits fold the rectangle or reach r <= 0 near (theta %g rad, rho %g)",
                                      p[0], p[1]);
            }
            if (st == CS_OK) csi_layout_fit_offsets(POLAR_SAMPLES, pts, k, L.offsets + k * (i - cu));
        }
    for (int64_t v = 0; v < L.nnodes && st == CS_OK; ++v)
        if (!polar_to_plane(&c, tr + 2 * v, L.xy + 2 * v))
            st = cs_error_set(err, CS_ERR_INVALID,
                              "polar annulus: the edits fold the rectangle or reach r <= 0 at node %lld", (long long)v);
    cs_free(tr), cs_free(pts);
    if (st != CS_OK) {
        cs_layout_free(&L);
        return st;
    }
    *out = L;
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Composition */

cs_compose_def cs_compose_def_default(void)
{
    cs_compose_def d = {{0, 0}, {0, 1}, 1e-6, true};
    return d;
}

/* control polygon a, k control points, b of a segment (nodes pa, pb, offsets off) → pts */
static void control_polygon(const double *pa, const double *pb, int64_t k, const double *off, double *pts)
{
    double e[2] = {pb[0] - pa[0], pb[1] - pa[1]}, len = hypot(e[0], e[1]);
    double n[2] = {len > 0 ? -e[1] / len : 0, len > 0 ? e[0] / len : 0};
    pts[0] = pa[0], pts[1] = pa[1];
    for (int64_t i = 1; i <= k; ++i) {
        double f = (double)i / (double)(k + 1);
        pts[2 * i] = pa[0] + f * e[0] + off[i - 1] * n[0], pts[2 * i + 1] = pa[1] + f * e[1] + off[i - 1] * n[1];
    }
    pts[2 * (k + 1)] = pb[0], pts[2 * (k + 1) + 1] = pb[1];
}

/* proper crossing of chords pq and rs (not at a shared end, collinear overlaps not reported) */
static bool chords_cross(const double *p, const double *q, const double *r, const double *s, double tol)
{
    double l1 = hypot(q[0] - p[0], q[1] - p[1]), l2 = hypot(s[0] - r[0], s[1] - r[1]);
#define ORIENT(a, b, c) (((b)[0] - (a)[0]) * ((c)[1] - (a)[1]) - ((b)[1] - (a)[1]) * ((c)[0] - (a)[0]))
    double o1 = ORIENT(p, q, r), o2 = ORIENT(p, q, s), o3 = ORIENT(r, s, p), o4 = ORIENT(r, s, q);
#undef ORIENT
    double e1 = tol * l1, e2 = tol * l2;
    return ((o1 > e1 && o2 < -e1) || (o1 < -e1 && o2 > e1)) && ((o3 > e2 && o4 < -e2) || (o3 < -e2 && o4 > e2));
}

/* distance from x to chord ab when its projection is strictly inside (away from the ends by tol), else INF */
static double chord_inner_distance(const double *x, const double *a, const double *b, double tol)
{
    double e[2] = {b[0] - a[0], b[1] - a[1]}, l2 = e[0] * e[0] + e[1] * e[1];
    if (!(l2 > 0)) return INFINITY;
    double t = ((x[0] - a[0]) * e[0] + (x[1] - a[1]) * e[1]) / l2, l = sqrt(l2);
    if (t * l <= tol || (1 - t) * l <= tol) return INFINITY;
    return fabs(e[0] * (x[1] - a[1]) - e[1] * (x[0] - a[0])) / l;
}

typedef struct comp_run {
    int64_t start, len; /* nodes run_nodes[start ..), offsets run_off[k (start - index) ..) */
    int64_t off;        /* first offset index (k per segment) */
    int family, part;   /* part 0 = A, 1 = B */
} comp_run;

typedef struct comp_ws {
    int64_t nA, nB, k;
    double *xy;       /* nA + nB nodes (merged B nodes unused) */
    int64_t *gid;     /* B node → global node (nA + v, or the A node it merges into) */
    int64_t *nodes;   /* run nodes */
    double *off;      /* run offsets */
    comp_run *runs;
    int64_t nruns, nnodes_used, noff_used;
    int64_t *link;    /* 2 nruns: run end (2 r + e) → joined run end, or -1 */
    int64_t *uf;      /* union-find over runs */
    int64_t *cnt;     /* per global node: curve memberships */
    bool *inner;      /* per global node: interior to some curve */
} comp_ws;

static void comp_ws_free(comp_ws *w)
{
    cs_free(w->xy), cs_free(w->gid), cs_free(w->nodes), cs_free(w->off), cs_free(w->runs), cs_free(w->link), cs_free(w->uf);
    cs_free(w->cnt), cs_free(w->inner);
}

static int64_t uf_find(int64_t *uf, int64_t x)
{
    while (uf[x] != x) x = uf[x] = uf[uf[x]];
    return x;
}

/* runs of kept segments of layout L (part) */
static void add_runs(comp_ws *w, const cs_layout *L, int part, const bool *keep_seg)
{
    const int64_t k = w->k;
    for (int64_t c = 0; c < L->ncurves; ++c) {
        int64_t i0 = L->curve_start[c], n = L->curve_start[c + 1] - i0 - 1, r0 = 0;
        /* a closed curve is walked from after a cut segment, so that what is kept of it around its
         * first node is one run (kept whole, it stays closed: first node again at the end) */
        if (csi_layout_curve_closed(L, c))
            for (int64_t t = 0; t < n; ++t)
                if (!keep_seg[i0 - c + t]) {
                    r0 = t;
                    break;
                }
        for (int64_t t = 0; t < n;) {
            int64_t i = i0 + (r0 + t) % n;
            if (!keep_seg[i - c]) { ++t; continue; }
            comp_run *r = w->runs + w->nruns++;
            r->start = w->nnodes_used, r->off = w->noff_used, r->family = L->family[c], r->part = part, r->len = 0;
            for (;;) {
                i = i0 + (r0 + t) % n;
                int64_t v = L->curve_nodes[i];
                w->nodes[w->nnodes_used++] = part == 0 ? v : w->gid[v], ++r->len;
                memcpy(w->off + k * w->noff_used++, L->offsets + k * (i - c), sizeof(double) * (size_t)k);
                ++t;
                if (!(t < n && keep_seg[i0 - c + (r0 + t) % n])) break;
            }
            int64_t v = L->curve_nodes[i + 1];
            w->nodes[w->nnodes_used++] = part == 0 ? v : w->gid[v], ++r->len;
        }
    }
}

static int64_t run_end_node(const comp_ws *w, int64_t r, int e)
{
    const comp_run *R = w->runs + r;
    return w->nodes[R->start + (e ? R->len - 1 : 0)];
}

cs_status cs_layout_compose(const cs_layout *A, const cs_layout *B, const cs_compose_def *def, cs_layout *out,
                            cs_error *err)
{
    if (!A || !B || !def || !out) return cs_error_set(err, CS_ERR_INVALID, "compose: NULL argument");
    memset(out, 0, sizeof *out);
    if (A->control_points != B->control_points)
        return cs_error_set(err, CS_ERR_INVALID, "compose: the layouts have different control points per segment (%lld, %lld)",
                            (long long)A->control_points, (long long)B->control_points);
    double v5[5] = {def->point[0], def->point[1], def->direction[0], def->direction[1], def->tol};
    double dl = hypot(def->direction[0], def->direction[1]);
    if (!cs_all_finite(v5, 5) || !(dl > 0) || !(def->tol > 0))
        return cs_error_set(err, CS_ERR_INVALID, "compose: the cut needs a finite point, a nonzero direction and tol > 0");
    if (A->nnodes < 1 || B->nnodes < 1 || A->ncurves < 1 || B->ncurves < 1)
        return cs_error_set(err, CS_ERR_INVALID, "compose: empty layout");
    const double n[2] = {-def->direction[1] / dl, def->direction[0] / dl}, tol = def->tol;
    const int64_t nA = A->nnodes, nB = B->nnodes, k = A->control_points;
    const int64_t nsA = cs_layout_nsegments(A), nsB = cs_layout_nsegments(B), ns = nsA + nsB;
    comp_ws w;
    memset(&w, 0, sizeof w);
    w.nA = nA, w.nB = nB, w.k = k;
    w.xy = cs_malloc(sizeof(double) * 2 * (size_t)(nA + nB));
    w.gid = cs_malloc(sizeof(int64_t) * (size_t)nB);
    w.nodes = cs_malloc(sizeof(int64_t) * (size_t)(2 * ns + 1));
    w.off = cs_malloc(sizeof(double) * (size_t)(k * ns + 1));
    w.runs = cs_malloc(sizeof(comp_run) * (size_t)(ns + 1));
    w.link = cs_malloc(sizeof(int64_t) * (size_t)(2 * ns + 2));
    w.uf = cs_malloc(sizeof(int64_t) * (size_t)(ns + 1));
    w.cnt = cs_calloc((size_t)(nA + nB), sizeof(int64_t));
    w.inner = cs_calloc((size_t)(nA + nB), sizeof(bool));
    bool *keepA = cs_calloc((size_t)nsA + 1, sizeof(bool)), *keepB = cs_calloc((size_t)nsB + 1, sizeof(bool));
    double *sA = cs_malloc(sizeof(double) * (size_t)nA), *sB = cs_malloc(sizeof(double) * (size_t)nB);
    bool *usedA = cs_calloc((size_t)nA, sizeof(bool)), *usedB = cs_calloc((size_t)nB, sizeof(bool));
    int64_t *mergedA = cs_malloc(sizeof(int64_t) * (size_t)nA); /* A node → B node merged into it, or -1 */
    cs_status st = CS_OK;
    if (!w.xy || !w.gid || !w.nodes || !w.off || !w.runs || !w.link || !w.uf || !w.cnt || !w.inner || !keepA || !keepB ||
        !sA || !sB || !usedA || !usedB || !mergedA)
        st = cs_error_set(err, CS_ERR_NOMEM, "compose: out of memory");
    if (st != CS_OK) goto done;
    memcpy(w.xy, A->xy, sizeof(double) * 2 * (size_t)nA), memcpy(w.xy + 2 * nA, B->xy, sizeof(double) * 2 * (size_t)nB);
    for (int64_t v = 0; v < nA; ++v)
        sA[v] = n[0] * (A->xy[2 * v] - def->point[0]) + n[1] * (A->xy[2 * v + 1] - def->point[1]), mergedA[v] = -1;
    for (int64_t v = 0; v < nB; ++v)
        sB[v] = n[0] * (B->xy[2 * v] - def->point[0]) + n[1] * (B->xy[2 * v + 1] - def->point[1]), w.gid[v] = nA + v;
    /* 1. cut */
    for (int64_t c = 0; c < A->ncurves; ++c)
        for (int64_t i = A->curve_start[c]; i + 1 < A->curve_start[c + 1]; ++i) {
            int64_t a = A->curve_nodes[i], b = A->curve_nodes[i + 1];
            if ((keepA[i - c] = sA[a] >= -tol && sA[b] >= -tol)) usedA[a] = usedA[b] = true;
        }
    for (int64_t c = 0; c < B->ncurves; ++c)
        for (int64_t i = B->curve_start[c]; i + 1 < B->curve_start[c + 1]; ++i) {
            int64_t a = B->curve_nodes[i], b = B->curve_nodes[i + 1];
            if ((keepB[i - c] = sB[a] <= tol && sB[b] <= tol)) usedB[a] = usedB[b] = true;
        }
    /* 2. merge the on-line nodes */
    int64_t nmerged = 0;
    for (int64_t vb = 0; vb < nB && st == CS_OK; ++vb) {
        if (!usedB[vb] || fabs(sB[vb]) > tol) continue;
        int64_t best = -1;
        double bd = INFINITY;
        for (int64_t va = 0; va < nA; ++va) {
            if (!usedA[va] || fabs(sA[va]) > tol) continue;
            double d = hypot(A->xy[2 * va] - B->xy[2 * vb], A->xy[2 * va + 1] - B->xy[2 * vb + 1]);
            if (d <= tol && d < bd) bd = d, best = va;
        }
        if (best < 0) continue;
        if (mergedA[best] >= 0)
            st = cs_error_set(err, CS_ERR_INVALID, "compose: nodes %lld and %lld of B both meet node %lld of A at (%g, %g)",
                              (long long)mergedA[best], (long long)vb, (long long)best, A->xy[2 * best], A->xy[2 * best + 1]);
        mergedA[best] = vb, w.gid[vb] = best, ++nmerged;
    }
    if (st == CS_OK && nmerged == 0)
        st = cs_error_set(err, CS_ERR_INVALID, "compose: the two parts share no node on the cut line (nothing to reconnect)");
    if (st != CS_OK) goto done;
    /* B segments duplicating an A segment along the cut */
    for (int64_t c = 0; c < B->ncurves; ++c)
        for (int64_t i = B->curve_start[c]; i + 1 < B->curve_start[c + 1]; ++i) {
            if (!keepB[i - c]) continue;
            int64_t ga = w.gid[B->curve_nodes[i]], gb = w.gid[B->curve_nodes[i + 1]];
            if (ga >= nA || gb >= nA) continue;
            for (int64_t cc = 0; cc < A->ncurves && keepB[i - c]; ++cc)
                for (int64_t j = A->curve_start[cc]; j + 1 < A->curve_start[cc + 1]; ++j) {
                    int64_t a = A->curve_nodes[j], b = A->curve_nodes[j + 1];
                    if (keepA[j - cc] && ((a == ga && b == gb) || (a == gb && b == ga))) {
                        keepB[i - c] = false;
                        break;
                    }
                }
        }
    /* on-line nodes of one part inside an on-line chord of the other; chords crossing */
    for (int part = 0; part < 2 && st == CS_OK; ++part) {
        const cs_layout *P = part ? B : A, *Q = part ? A : B;
        const double *sP = part ? sB : sA, *sQ = part ? sA : sB;
        const bool *keepQ = part ? keepA : keepB;
        const bool *usedP = part ? usedB : usedA;
        for (int64_t v = 0; v < P->nnodes && st == CS_OK; ++v) {
            if (!usedP[v] || fabs(sP[v]) > tol || (part == 0 ? mergedA[v] >= 0 : w.gid[v] < nA)) continue;
            for (int64_t c = 0; c < Q->ncurves && st == CS_OK; ++c)
                for (int64_t i = Q->curve_start[c]; i + 1 < Q->curve_start[c + 1]; ++i) {
                    int64_t a = Q->curve_nodes[i], b = Q->curve_nodes[i + 1];
                    if (!keepQ[i - c] || fabs(sQ[a]) > tol || fabs(sQ[b]) > tol) continue;
                    if (chord_inner_distance(P->xy + 2 * v, Q->xy + 2 * a, Q->xy + 2 * b, tol) <= tol) {
                        st = cs_error_set(err, CS_ERR_INVALID,
                                          "compose: node %lld of %c at (%g, %g) lies on a segment of %c along the cut without "
                                          "a node there (the spacings along the cut do not match)",
                                          (long long)v, part ? 'B' : 'A', P->xy[2 * v], P->xy[2 * v + 1], part ? 'A' : 'B');
                        break;
                    }
                }
        }
    }
    for (int64_t ca = 0; ca < A->ncurves && st == CS_OK; ++ca)
        for (int64_t i = A->curve_start[ca]; i + 1 < A->curve_start[ca + 1] && st == CS_OK; ++i) {
            if (!keepA[i - ca]) continue;
            int64_t a = A->curve_nodes[i], b = A->curve_nodes[i + 1];
            for (int64_t cb = 0; cb < B->ncurves && st == CS_OK; ++cb)
                for (int64_t j = B->curve_start[cb]; j + 1 < B->curve_start[cb + 1]; ++j) {
                    if (!keepB[j - cb]) continue;
                    int64_t c = B->curve_nodes[j], d = B->curve_nodes[j + 1];
                    if (w.gid[c] == a || w.gid[c] == b || w.gid[d] == a || w.gid[d] == b) continue;
                    if (chords_cross(A->xy + 2 * a, A->xy + 2 * b, B->xy + 2 * c, B->xy + 2 * d, 1e-12)) {
                        st = cs_error_set(err, CS_ERR_INVALID,
                                          "compose: segment %lld-%lld of A crosses segment %lld-%lld of B near (%g, %g): "
                                          "the parts overlap across the cut",
                                          (long long)a, (long long)b, (long long)c, (long long)d, A->xy[2 * a], A->xy[2 * a + 1]);
                        break;
                    }
                }
        }
    if (st != CS_OK) goto done;
    /* runs */
    add_runs(&w, A, 0, keepA);
    add_runs(&w, B, 1, keepB);
    if (w.nruns == 0) {
        st = cs_error_set(err, CS_ERR_INVALID, "compose: the cut leaves no segment");
        goto done;
    }
    /* 3. reconnect: pair run ends at merged nodes */
    for (int64_t r = 0; r < w.nruns; ++r) w.link[2 * r] = w.link[2 * r + 1] = -1, w.uf[r] = r;
    if (def->join) {
        for (int64_t ra = 0; ra < w.nruns && st == CS_OK; ++ra) {
            if (w.runs[ra].part != 0) continue;
            for (int ea = 0; ea < 2 && st == CS_OK; ++ea) {
                int64_t v = run_end_node(&w, ra, ea);
                if (mergedA[v] < 0 || w.link[2 * ra + ea] >= 0) continue;
                int64_t cand = -1, ncand = 0;
                for (int64_t rb = 0; rb < w.nruns; ++rb) {
                    if (w.runs[rb].part != 1 || w.runs[rb].family != w.runs[ra].family) continue;
                    for (int eb = 0; eb < 2; ++eb)
                        if (run_end_node(&w, rb, eb) == v && w.link[2 * rb + eb] < 0) cand = 2 * rb + eb, ++ncand;
                }
                if (ncand == 0) continue;
                if (ncand > 1) {
                    st = cs_error_set(err, CS_ERR_INVALID,
                                      "compose: at (%g, %g) several curves of B of family %d could continue a curve of A",
                                      w.xy[2 * v], w.xy[2 * v + 1], w.runs[ra].family);
                    break;
                }
                int64_t rb = cand / 2;
                if (uf_find(w.uf, ra) == uf_find(w.uf, rb)) {
                    st = cs_error_set(err, CS_ERR_INVALID,
                                      "compose: reconnecting at (%g, %g) would close a curve into a loop (give join = false "
                                      "or another cut)",
                                      w.xy[2 * v], w.xy[2 * v + 1]);
                    break;
                }
                w.uf[uf_find(w.uf, ra)] = uf_find(w.uf, rb);
                w.link[2 * ra + ea] = cand, w.link[cand] = 2 * ra + ea;
            }
        }
    }
    if (st != CS_OK) goto done;
    /* chains → curves (node lists with offsets, into temporary arrays) */
    {
        int64_t *cn = cs_malloc(sizeof(int64_t) * (size_t)(w.nnodes_used + 1)), *cs = cs_malloc(sizeof(int64_t) * (size_t)(w.nruns + 2));
        int *cf = cs_malloc(sizeof(int) * (size_t)(w.nruns + 1));
        double *co = cs_malloc(sizeof(double) * (size_t)(k * ns + 1));
        bool *done_run = cs_calloc((size_t)w.nruns, sizeof(bool));
        double *poly = cs_malloc(sizeof(double) * 2 * (size_t)((k + 1) * ns + 2)), *seg = cs_malloc(sizeof(double) * 2 * (size_t)(k + 2));
        int64_t *renum = cs_malloc(sizeof(int64_t) * (size_t)(nA + nB));
        if (!cn || !cs || !cf || !co || !done_run || !poly || !seg || !renum) {
            st = cs_error_set(err, CS_ERR_NOMEM, "compose: out of memory");
        }
        int64_t nc = 0, p = 0, so = 0;
        for (int64_t r0 = 0; r0 < w.nruns && st == CS_OK; ++r0) {
            if (done_run[r0]) continue;
            /* walk back to the chain's free end */
            int64_t r = r0;
            int e = 0; /* entering end of r */
            for (int64_t guard = 0; guard <= w.nruns; ++guard) {
                int64_t l = w.link[2 * r + e];
                if (l < 0) break;
                r = l / 2, e = 1 - (int)(l % 2);
            }
            cs[nc] = p, cf[nc] = w.runs[r].family;
            for (bool first = true;; first = false) {
                const comp_run *R = w.runs + r;
                done_run[r] = true;
                for (int64_t j = first ? 0 : 1; j < R->len; ++j) cn[p++] = w.nodes[R->start + (e == 0 ? j : R->len - 1 - j)];
                for (int64_t s = 0; s < R->len - 1; ++s) {
                    const double *src = w.off + k * (R->off + (e == 0 ? s : R->len - 2 - s));
                    for (int64_t i = 0; i < k; ++i) co[k * so + i] = e == 0 ? src[i] : -src[k - 1 - i];
                    ++so;
                }
                int64_t l = w.link[2 * r + (1 - e)];
                if (l < 0) break;
                r = l / 2, e = (int)(l % 2);
            }
            cs[++nc] = p;
        }
        /* memberships */
        for (int64_t c = 0; c < nc && st == CS_OK; ++c)
            for (int64_t i = cs[c]; i < cs[c + 1]; ++i) {
                int64_t v = cn[i];
                ++w.cnt[v];
                if (i > cs[c] && i + 1 < cs[c + 1]) w.inner[v] = true;
            }
        for (int64_t v = 0; v < nA + nB && st == CS_OK; ++v)
            if (w.cnt[v] > 2)
                st = cs_error_set(err, CS_ERR_INVALID, "compose: node at (%g, %g) would be on %lld curves (at most 2)", w.xy[2 * v],
                                  w.xy[2 * v + 1], (long long)w.cnt[v]);
        /* 4. output: nodes inside a single curve merged away */
        if (st == CS_OK) {
            int64_t nout_cn = 0, nv = 0;
            for (int64_t v = 0; v < nA + nB; ++v) renum[v] = -1;
            for (int64_t c = 0; c < nc; ++c)
                for (int64_t i = cs[c]; i < cs[c + 1]; ++i) {
                    int64_t v = cn[i];
                    bool through = i > cs[c] && i + 1 < cs[c + 1] && w.cnt[v] == 1;
                    if (!through) ++nout_cn, renum[v] = 0;
                }
            for (int64_t v = 0; v < nA + nB; ++v)
                if (renum[v] == 0) renum[v] = nv++;
            if (!csi_layout_alloc(out, nv, nc, nout_cn, k, 0)) st = cs_error_set(err, CS_ERR_NOMEM, "compose: out of memory");
            for (int64_t v = 0; v < nA + nB && st == CS_OK; ++v)
                if (renum[v] >= 0) out->xy[2 * renum[v]] = w.xy[2 * v], out->xy[2 * renum[v] + 1] = w.xy[2 * v + 1];
            int64_t q = 0, oseg = 0, iseg = 0;
            for (int64_t c = 0; c < nc && st == CS_OK; ++c) {
                out->curve_start[c] = q, out->family[c] = cf[c];
                out->curve_nodes[q++] = renum[cn[cs[c]]];
                int64_t npl = 0, nsub = 0;
                for (int64_t i = cs[c] + 1; i < cs[c + 1]; ++i, ++iseg) {
                    control_polygon(w.xy + 2 * cn[i - 1], w.xy + 2 * cn[i], k, co + k * iseg, seg);
                    memcpy(poly + 2 * npl, seg + (npl ? 2 : 0), sizeof(double) * 2 * (size_t)(k + (npl ? 1 : 2)));
                    npl += npl ? k + 1 : k + 2, ++nsub;
                    int64_t v = cn[i];
                    bool through = i + 1 < cs[c + 1] && w.cnt[v] == 1;
                    if (through) continue;
                    out->curve_nodes[q++] = renum[v];
                    if (nsub == 1) memcpy(out->offsets + k * oseg, co + k * iseg, sizeof(double) * (size_t)k);
                    else csi_layout_fit_offsets(npl, poly, k, out->offsets + k * oseg);
                    ++oseg, npl = 0, nsub = 0;
                }
            }
            if (st == CS_OK) {
                out->curve_start[nc] = q;
                csi_layout_finish(out);
            }
        }
        cs_free(cn), cs_free(cs), cs_free(cf), cs_free(co), cs_free(done_run), cs_free(poly), cs_free(seg), cs_free(renum);
    }
done:
    comp_ws_free(&w);
    cs_free(keepA), cs_free(keepB), cs_free(sA), cs_free(sB), cs_free(usedA), cs_free(usedB), cs_free(mergedA);
    if (st != CS_OK) cs_layout_free(out);
    return st;
}

cs_status cs_layout_from_design(const cs_design *d, const double *q, const int *family, cs_layout *out, cs_error *err)
{
    if (!d || !q || !out) return cs_error_set(err, CS_ERR_INVALID, "layout: NULL argument");
    memset(out, 0, sizeof *out);
    const int64_t nn = cs_design_nnodes(d), nc = cs_design_ncurves(d), ns = cs_design_nsegments(d);
    const int64_t k = ns > 0 ? (cs_design_nvars(d) - 2 * nn) / ns : 0;
    if (!csi_layout_alloc(out, nn, nc, ns + nc, k, 0)) return cs_error_set(err, CS_ERR_NOMEM, "layout: out of memory");
    memcpy(out->xy, q, sizeof(double) * 2 * (size_t)nn);
    int64_t p = 0, prev = -1;
    for (int64_t s = 0; s < ns; ++s) {
        int64_t c, a, b;
        cs_design_segment(d, s, &c, &a, &b);
        if (c != prev) { /* segments are numbered curve by curve */
            out->curve_start[c] = p, out->family[c] = family ? family[c] : 0;
            out->curve_nodes[p++] = a;
            prev = c;
        }
        out->curve_nodes[p++] = b;
        memcpy(out->offsets + k * s, q + cs_design_offset_index(d, s), sizeof(double) * (size_t)k);
    }
    out->curve_start[nc] = p;
    csi_layout_finish(out);
    return CS_OK;
}
