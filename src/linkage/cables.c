/* Cables of a linkage (include/cshell/linkage_cables.h): tension-only springs between position
 * variables of q or a fixed anchor; linkage_model.c adds their energy, gradient and Hessian with
 * the other terms in q (csi_lk_attraction), and the Hessian pattern holds their blocks. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/linkage_cables.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"

struct csi_lk_cables {
    int64_t n;
    int64_t *off;         /* n + 1: cable c's points are off[c] .. off[c + 1] − 1, from, via..., to */
    int64_t *at;          /* off[n]: q index of each point's first coordinate, -1 for an anchor */
    double *anchor;       /* 3 off[n]: the anchor of each point (where at = -1) */
    double *ea, *lhat;    /* n: stiffness EA and rest length L̂ */
    cs_linkage_cable_def *defs; /* n: as set, rest lengths resolved, via pointing into via */
    cs_cable_end *via;    /* the defs' via points, cable by cable */
    double *work;         /* 7 max points: ∂ℓ/∂x of every point, pieces' unit vectors and lengths */
    double s;             /* shortening */
};

cs_linkage_cable_def cs_linkage_cable_def_default(void)
{
    cs_linkage_cable_def d;
    memset(&d, 0, sizeof d);
    d.rest_length = NAN;
    return d;
}

void csi_lk_cables_destroy(csi_lk_cables **c)
{
    if (!c || !*c) return;
    cs_free((*c)->off), cs_free((*c)->at), cs_free((*c)->anchor), cs_free((*c)->ea), cs_free((*c)->lhat);
    cs_free((*c)->defs), cs_free((*c)->via), cs_free((*c)->work);
    cs_free(*c);
    *c = NULL;
}

/* The name of point k of a cable with nvia via points: "from", "via[i]" or "to". */
static const char *end_name(int64_t k, int64_t nvia, char buf[32])
{
    if (k == 0) return "from";
    if (k > nvia) return "to";
    snprintf(buf, 32, "via[%lld]", (long long)(k - 1));
    return buf;
}

/* q index of an end's first coordinate (-1 for an anchor), or CS_ERR_INVALID naming the field. */
static cs_status end_index(const cs_linkage *lk, const cs_cable_end *e, int64_t c, const char *name, int64_t *at,
                           cs_error *err)
{
    *at = -1;
    switch (e->kind) {
    case CS_CABLE_JOINT:
        if (e->joint < 0 || e->joint >= lk->nj)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: joint %lld out of range (%lld joints)",
                                (long long)c, name, (long long)e->joint, (long long)lk->nj);
        *at = CS_JV_N * e->joint + CS_JV_P;
        return CS_OK;
    case CS_CABLE_VERTEX: {
        if (e->segment < 0 || e->segment >= lk->ns)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: segment %lld out of range (%lld segments)",
                                (long long)c, name, (long long)e->segment, (long long)lk->ns);
        const csi_lk_segment *sg = &lk->segs[e->segment];
        int64_t nv = cs_rod_nvertices(sg->rod);
        if (e->vertex < 0 || e->vertex >= nv)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: vertex %lld out of range (%lld vertices)",
                                (long long)c, name, (long long)e->vertex, (long long)nv);
        if (sg->map[3 * e->vertex] < 0)
            return cs_error_set(err, CS_ERR_INVALID,
                                "cable %lld: %s: vertex %lld of segment %lld is on a joint edge (attach the cable "
                                "to the joint)", (long long)c, name, (long long)e->vertex, (long long)e->segment);
        *at = sg->map[3 * e->vertex];
        return CS_OK;
    }
    case CS_CABLE_ANCHOR:
        if (!cs_all_finite(e->point, 3))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: anchor is not finite", (long long)c, name);
        return CS_OK;
    }
    return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: unknown end kind %d", (long long)c, name, (int)e->kind);
}

/* Number of points of cable c. */
static int64_t npoints(const csi_lk_cables *cb, int64_t c) { return cb->off[c + 1] - cb->off[c]; }

/* Position of point k of cable c at q. */
static const double *point(const csi_lk_cables *cb, int64_t c, int64_t k, const double *q)
{
    int64_t i = cb->at[cb->off[c] + k];
    return i >= 0 ? q + i : cb->anchor + 3 * (cb->off[c] + k);
}

/* Length ℓ = Σ_k |x_{k+1} − x_k| of cable c at q; with work, also its gradient ∂ℓ/∂x_k = u_{k−1} − u_k
 * (3 per point, from work), the pieces' unit vectors u_k (3 per piece, from work + 3 np) and lengths
 * l_k (from work + 6 np). */
static double span(const csi_lk_cables *cb, int64_t c, const double *q, double *work)
{
    int64_t np = npoints(cb, c);
    double l = 0;
    if (work) memset(work, 0, sizeof(double) * 3 * (size_t)np);
    for (int64_t k = 0; k + 1 < np; ++k) {
        double d[3];
        v3_sub(point(cb, c, k + 1, q), point(cb, c, k, q), d);
        double lk = v3_norm(d);
        l += lk;
        if (!work) continue;
        double *u = work + 3 * np + 3 * k;
        for (int a = 0; a < 3; ++a) u[a] = lk > 0 ? d[a] / lk : 0.0;
        work[6 * np + k] = lk;
        for (int a = 0; a < 3; ++a) work[3 * k + a] -= u[a], work[3 * (k + 1) + a] += u[a];
    }
    return l;
}

static double rest(const csi_lk_cables *cb, int64_t c) { return (1.0 - cb->s) * cb->lhat[c]; }

/* Point k of def's polyline: from, via[k − 1], to. */
static const cs_cable_end *def_point(const cs_linkage_cable_def *d, int64_t k)
{
    return k == 0 ? &d->from : k > d->nvia ? &d->to : &d->via[k - 1];
}

/* The points of cable c (from d) at off[c] ..; CS_ERR_INVALID naming the field. */
static cs_status build_points(const cs_linkage *lk, const cs_linkage_cable_def *d, int64_t c, csi_lk_cables *cb,
                              cs_error *err)
{
    int64_t o = cb->off[c], np = d->nvia + 2;
    char buf[32];
    for (int64_t k = 0; k < np; ++k) {
        const cs_cable_end *e = def_point(d, k);
        const char *name = end_name(k, d->nvia, buf);
        if (k > 0 && k <= d->nvia && e->kind == CS_CABLE_ANCHOR)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: a via point must be a joint or a rod vertex",
                                (long long)c, name);
        cs_status st = end_index(lk, e, c, name, &cb->at[o + k], err);
        if (st != CS_OK) return st;
        if (e->kind == CS_CABLE_ANCHOR) v3_copy(e->point, cb->anchor + 3 * (o + k));
        for (int64_t m = 0; m < k && cb->at[o + k] >= 0; ++m) {
            if (cb->at[o + m] != cb->at[o + k]) continue;
            if (np == 2)
                return cs_error_set(err, CS_ERR_INVALID, "cable %lld: from and to are the same point", (long long)c);
            char other[32];
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s is the same point as %s (a cable passes a point "
                                "once)", (long long)c, name, end_name(m, d->nvia, other));
        }
    }
    if (np == 2 && cb->at[o] < 0 && cb->at[o + 1] < 0) /* a threaded cable is on the linkage at its via points */
        return cs_error_set(err, CS_ERR_INVALID, "cable %lld: both ends are anchors (one must be on the linkage)",
                            (long long)c);
    return CS_OK;
}

static cs_status build(const cs_linkage *lk, int64_t n, const cs_linkage_cable_def *defs, csi_lk_cables *cb,
                       cs_error *err)
{
    cb->n = n;
    int64_t nvia = 0, maxnp = 2;
    for (int64_t c = 0; c < n; ++c) {
        if (defs[c].nvia < 0 || (defs[c].nvia > 0 && !defs[c].via))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: via: negative count or NULL array", (long long)c);
        nvia += defs[c].nvia;
        if (defs[c].nvia + 2 > maxnp) maxnp = defs[c].nvia + 2;
    }
    int64_t npt = nvia + 2 * n;
    cb->off = cs_malloc(sizeof(int64_t) * (size_t)(n + 1));
    cb->at = cs_malloc(sizeof(int64_t) * (size_t)npt);
    cb->anchor = cs_calloc(3 * (size_t)npt, sizeof(double));
    cb->ea = cs_malloc(sizeof(double) * (size_t)n);
    cb->lhat = cs_malloc(sizeof(double) * (size_t)n);
    cb->defs = cs_malloc(sizeof *cb->defs * (size_t)n);
    cb->via = cs_malloc(sizeof *cb->via * (size_t)(nvia > 0 ? nvia : 1));
    cb->work = cs_malloc(sizeof(double) * 7 * (size_t)maxnp);
    if (!cb->off || !cb->at || !cb->anchor || !cb->ea || !cb->lhat || !cb->defs || !cb->via || !cb->work)
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory setting linkage cables");
    cb->off[0] = 0;
    for (int64_t c = 0, v = 0; c < n; v += defs[c].nvia, ++c) {
        const cs_linkage_cable_def *d = &defs[c];
        cb->off[c + 1] = cb->off[c] + d->nvia + 2;
        cs_status st = build_points(lk, d, c, cb, err);
        if (st != CS_OK) return st;
        if (!(isfinite(d->stiffness) && d->stiffness > 0))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: stiffness must be finite and > 0 (got %g)",
                                (long long)c, d->stiffness);
        double l = span(cb, c, lk->q, NULL);
        double L = isnan(d->rest_length) ? l : d->rest_length;
        if (!(isfinite(L) && L > 0))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: rest_length must be finite and > 0 (got %g%s)",
                                (long long)c, L, isnan(d->rest_length) ? ": the ends coincide" : "");
        cb->ea[c] = d->stiffness, cb->lhat[c] = L;
        cb->defs[c] = *d, cb->defs[c].rest_length = L;
        if (d->nvia > 0) memcpy(cb->via + v, d->via, sizeof *cb->via * (size_t)d->nvia);
        cb->defs[c].via = d->nvia > 0 ? cb->via + v : NULL;
    }
    return CS_OK;
}

cs_status cs_linkage_set_cables(cs_linkage *lk, int64_t n, const cs_linkage_cable_def *cables, cs_error *err)
{
    if (!lk || n < 0 || (n > 0 && !cables))
        return cs_error_set(err, CS_ERR_INVALID, "linkage cables: NULL linkage, negative count or NULL array");
    csi_lk_cables *cb = NULL;
    if (n > 0) {
        if (!(cb = cs_calloc(1, sizeof *cb))) return cs_error_set(err, CS_ERR_NOMEM, "out of memory setting cables");
        cs_status st = build(lk, n, cables, cb, err);
        if (st != CS_OK) {
            csi_lk_cables_destroy(&cb);
            return st;
        }
    }
    csi_lk_cables *old = lk->cables;
    lk->cables = cb;
    cs_status st = csi_lk_rebuild_pattern(lk, err);
    if (st != CS_OK) { /* back to the cables and pattern as they were */
        lk->cables = old;
        csi_lk_cables_destroy(&cb);
        cs_error e;
        csi_lk_rebuild_pattern(lk, &e);
        return st;
    }
    csi_lk_cables_destroy(&old);
    lk->finite_known = false;
    return CS_OK;
}

int64_t cs_linkage_ncables(const cs_linkage *lk) { return lk->cables ? lk->cables->n : 0; }

void cs_linkage_cables_get(const cs_linkage *lk, int64_t n, cs_linkage_cable_def *out)
{
    CS_ASSERT(n >= cs_linkage_ncables(lk));
    if (lk->cables) memcpy(out, lk->cables->defs, sizeof *out * (size_t)lk->cables->n);
}

cs_status cs_linkage_set_cable_shortening(cs_linkage *lk, double s, cs_error *err)
{
    if (!lk || !(s >= 0 && s < 1))
        return cs_error_set(err, CS_ERR_INVALID, "cable shortening must be in [0, 1) (got %g)", s);
    if (!lk->cables) return cs_error_set(err, CS_ERR_INVALID, "cable shortening: the linkage has no cables");
    lk->cables->s = s;
    lk->finite_known = false;
    return CS_OK;
}

double cs_linkage_cable_shortening(const cs_linkage *lk) { return lk->cables ? lk->cables->s : 0.0; }

void cs_linkage_cable_rest_lengths(const cs_linkage *lk, double *L)
{
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) L[c] = rest(lk->cables, c);
}

void cs_linkage_cable_spans(const cs_linkage *lk, const double *q, double *l)
{
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) l[c] = span(lk->cables, c, q, NULL);
}

/* Tension of cable c at length l (0 when slack). */
static double tension(const csi_lk_cables *cb, int64_t c, double l)
{
    double L = rest(cb, c);
    return l > L ? cb->ea[c] * (l - L) / L : 0.0;
}

void cs_linkage_cable_tensions(const cs_linkage *lk, const double *q, double *t)
{
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) t[c] = tension(lk->cables, c, span(lk->cables, c, q, NULL));
}

double cs_linkage_cable_max_tension(const cs_linkage *lk, const double *q)
{
    double m = 0.0;
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c)
        m = fmax(m, tension(lk->cables, c, span(lk->cables, c, q, NULL)));
    return m;
}

double cs_linkage_cable_energy(const cs_linkage *lk, const double *q) { return csi_lk_cables_q(lk, q, NULL, NULL); }

void cs_linkage_cable_length_gradient(const cs_linkage *lk, const double *q, double *gL)
{
    const csi_lk_cables *cb = lk->cables;
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) {
        double l = span(cb, c, q, NULL), L = rest(cb, c);
        /* ∂/∂L of ½ (EA / L) (ℓ − L)² */
        gL[c] = l > L ? -cb->ea[c] * (l * l - L * L) / (2 * L * L) : 0.0;
    }
}

double cs_linkage_cable_shortening_force(const cs_linkage *lk, const double *q)
{
    const csi_lk_cables *cb = lk->cables;
    double f = 0;
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) {
        double l = span(cb, c, q, NULL), L = rest(cb, c);
        if (l > L) f += cb->ea[c] * (l * l - L * L) / (2 * L * L) * cb->lhat[c]; /* dL/ds = −L̂ */
    }
    return f;
}

void cs_linkage_cable_mixed(const cs_linkage *lk, const double *q, double *col)
{
    memset(col, 0, sizeof(double) * (size_t)lk->nvars);
    const csi_lk_cables *cb = lk->cables;
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) {
        double l = span(cb, c, q, cb->work), L = rest(cb, c);
        if (l < L) continue; /* slack; at ℓ = L the taut side (header note) */
        /* ∂g/∂s = ∂T/∂L (−L̂) ∂ℓ/∂x, ∂T/∂L = −EA ℓ / L² */
        double f = cb->ea[c] * l / (L * L) * cb->lhat[c];
        for (int64_t k = 0; k < npoints(cb, c); ++k) {
            int64_t i = cb->at[cb->off[c] + k];
            if (i >= 0) v3_axpy(col + i, f, cb->work + 3 * k, col + i);
        }
    }
}

/* The Hessian of cable c (taut, tension t, k = EA / L) into h, cb->work holding its span's
 * derivatives: k ∇ℓ ∇ℓᵀ + t ∇²ℓ, ∇²ℓ the pieces' (I − u uᵀ) / l_k blocks [P, −P; −P, P]. */
static void cable_hessian(const csi_lk_cables *cb, int64_t c, double k, double t, cs_sparse *h)
{
    int64_t np = npoints(cb, c);
    const int64_t *at = cb->at + cb->off[c];
    const double *G = cb->work, *U = cb->work + 3 * np, *len = cb->work + 6 * np;
    for (int64_t i = 0; i < np; ++i) {
        if (at[i] < 0) continue;
        for (int64_t j = i; j < np; ++j) {
            if (at[j] < 0) continue;
            double K[3][3];
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) K[a][b] = k * G[3 * i + a] * G[3 * j + b];
            /* the pieces touching both points: i − 1 and i on the diagonal, i between i and i + 1 */
            for (int64_t p = (i == j ? i - 1 : i); p <= i && j <= p + 1; ++p) {
                if (p < 0 || p + 1 >= np || len[p] <= 0) continue;
                double tl = (i == j ? t : -t) / len[p];
                const double *u = U + 3 * p;
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b) K[a][b] += tl * ((a == b ? 1.0 : 0.0) - u[a] * u[b]);
            }
            for (int a = 0; a < 3; ++a)
                for (int b = (i == j ? a : 0); b < 3; ++b) cs_sparse_add(h, at[i] + a, at[j] + b, K[a][b]);
        }
    }
}

double csi_lk_cables_q(const cs_linkage *lk, const double *q, double *g, cs_sparse *h)
{
    const csi_lk_cables *cb = lk->cables;
    if (!cb) return 0.0;
    double e = 0;
    for (int64_t c = 0; c < cb->n; ++c) {
        double l = span(cb, c, q, g || h ? cb->work : NULL), L = rest(cb, c);
        if (l < L) continue;
        double k = cb->ea[c] / L, t = k * (l - L);
        e += 0.5 * k * (l - L) * (l - L);
        if (g)
            for (int64_t p = 0; p < npoints(cb, c); ++p) {
                int64_t i = cb->at[cb->off[c] + p];
                if (i >= 0) v3_axpy(g + i, t, cb->work + 3 * p, g + i);
            }
        if (h) cable_hessian(cb, c, k, t, h); /* taut side at ℓ = L (header note) */
    }
    return e;
}

int64_t csi_lk_cables_pairs(const cs_linkage *lk, int64_t *rows, int64_t *cols)
{
    const csi_lk_cables *cb = lk->cables;
    int64_t m = 0;
    /* k ∇ℓ ∇ℓᵀ couples every two points of a cable on the linkage (a point's own block is its
     * joint's or vertex's, already in the pattern) */
    for (int64_t c = 0; cb && c < cb->n; ++c)
        for (int64_t i = cb->off[c]; i < cb->off[c + 1]; ++i)
            for (int64_t j = i + 1; j < cb->off[c + 1] && cb->at[i] >= 0; ++j) {
                if (cb->at[j] < 0) continue;
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b, ++m)
                        if (rows) rows[m] = cb->at[i] + a, cols[m] = cb->at[j] + b;
            }
    return m;
}

int64_t csi_lk_cables_snapshot_size(const cs_linkage *lk) { return lk->cables ? 1 : 0; }

double *csi_lk_cables_shortening_slot(cs_linkage *lk) { return lk->cables ? &lk->cables->s : NULL; }
