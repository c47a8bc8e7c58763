/* Cables of a linkage (include/cshell/linkage_cables.h): tension-only springs between position
 * variables of q or a fixed anchor; linkage_model.c adds their energy, gradient and Hessian with
 * the other terms in q (csi_lk_attraction), and the Hessian pattern holds their blocks. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/linkage_cables.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"

struct csi_lk_cables {
    int64_t n;
    int64_t *at;          /* 2 n: q index of each end's first coordinate, -1 for an anchor */
    double *anchor;       /* 6 n: the anchor of each end (where at = -1) */
    double *ea, *lhat;    /* n: stiffness EA and rest length L̂ */
    cs_linkage_cable_def *defs; /* n: as set, rest lengths resolved */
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
    cs_free((*c)->at), cs_free((*c)->anchor), cs_free((*c)->ea), cs_free((*c)->lhat), cs_free((*c)->defs);
    cs_free(*c);
    *c = NULL;
}

static const char *end_name(int k) { return k == 0 ? "from" : "to"; }

/* q index of an end's first coordinate (-1 for an anchor), or CS_ERR_INVALID naming the field. */
static cs_status end_index(const cs_linkage *lk, const cs_cable_end *e, int64_t c, int k, int64_t *at, cs_error *err)
{
    *at = -1;
    switch (e->kind) {
    case CS_CABLE_JOINT:
        if (e->joint < 0 || e->joint >= lk->nj)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: joint %lld out of range (%lld joints)",
                                (long long)c, end_name(k), (long long)e->joint, (long long)lk->nj);
        *at = CS_JV_N * e->joint + CS_JV_P;
        return CS_OK;
    case CS_CABLE_VERTEX: {
        if (e->segment < 0 || e->segment >= lk->ns)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: segment %lld out of range (%lld segments)",
                                (long long)c, end_name(k), (long long)e->segment, (long long)lk->ns);
        const csi_lk_segment *sg = &lk->segs[e->segment];
        int64_t nv = cs_rod_nvertices(sg->rod);
        if (e->vertex < 0 || e->vertex >= nv)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: vertex %lld out of range (%lld vertices)",
                                (long long)c, end_name(k), (long long)e->vertex, (long long)nv);
        if (sg->map[3 * e->vertex] < 0)
            return cs_error_set(err, CS_ERR_INVALID,
                                "cable %lld: %s: vertex %lld of segment %lld is on a joint edge (attach the cable "
                                "to the joint)", (long long)c, end_name(k), (long long)e->vertex, (long long)e->segment);
        *at = sg->map[3 * e->vertex];
        return CS_OK;
    }
    case CS_CABLE_ANCHOR:
        if (!cs_all_finite(e->point, 3))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: anchor is not finite", (long long)c, end_name(k));
        return CS_OK;
    }
    return cs_error_set(err, CS_ERR_INVALID, "cable %lld: %s: unknown end kind %d", (long long)c, end_name(k),
                        (int)e->kind);
}

/* Position of end k of cable c at q. */
static const double *end_point(const csi_lk_cables *cb, int64_t c, int k, const double *q)
{
    int64_t i = cb->at[2 * c + k];
    return i >= 0 ? q + i : cb->anchor + 6 * c + 3 * k;
}

/* Span ℓ and unit vector u from the first end to the second of cable c at q. */
static double span(const csi_lk_cables *cb, int64_t c, const double *q, double u[3])
{
    double d[3];
    v3_sub(end_point(cb, c, 1, q), end_point(cb, c, 0, q), d);
    double l = v3_norm(d);
    for (int a = 0; a < 3; ++a) u[a] = l > 0 ? d[a] / l : 0.0;
    return l;
}

static double rest(const csi_lk_cables *cb, int64_t c) { return (1.0 - cb->s) * cb->lhat[c]; }

static cs_status build(const cs_linkage *lk, int64_t n, const cs_linkage_cable_def *defs, csi_lk_cables *cb,
                       cs_error *err)
{
    cb->n = n;
    cb->at = cs_malloc(sizeof(int64_t) * 2 * (size_t)n);
    cb->anchor = cs_calloc(6 * (size_t)n, sizeof(double));
    cb->ea = cs_malloc(sizeof(double) * (size_t)n);
    cb->lhat = cs_malloc(sizeof(double) * (size_t)n);
    cb->defs = cs_malloc(sizeof *cb->defs * (size_t)n);
    if (!cb->at || !cb->anchor || !cb->ea || !cb->lhat || !cb->defs)
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory setting linkage cables");
    for (int64_t c = 0; c < n; ++c) {
        const cs_linkage_cable_def *d = &defs[c];
        for (int k = 0; k < 2; ++k) {
            const cs_cable_end *e = k == 0 ? &d->from : &d->to;
            cs_status st = end_index(lk, e, c, k, &cb->at[2 * c + k], err);
            if (st != CS_OK) return st;
            if (e->kind == CS_CABLE_ANCHOR) v3_copy(e->point, cb->anchor + 6 * c + 3 * k);
        }
        if (cb->at[2 * c] < 0 && cb->at[2 * c + 1] < 0)
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: both ends are anchors (one must be on the linkage)",
                                (long long)c);
        if (cb->at[2 * c] >= 0 && cb->at[2 * c] == cb->at[2 * c + 1])
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: from and to are the same point", (long long)c);
        if (!(isfinite(d->stiffness) && d->stiffness > 0))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: stiffness must be finite and > 0 (got %g)",
                                (long long)c, d->stiffness);
        double u[3], l = span(cb, c, lk->q, u);
        double L = isnan(d->rest_length) ? l : d->rest_length;
        if (!(isfinite(L) && L > 0))
            return cs_error_set(err, CS_ERR_INVALID, "cable %lld: rest_length must be finite and > 0 (got %g%s)",
                                (long long)c, L, isnan(d->rest_length) ? ": the ends coincide" : "");
        cb->ea[c] = d->stiffness, cb->lhat[c] = L;
        cb->defs[c] = *d, cb->defs[c].rest_length = L;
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
    double u[3];
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) l[c] = span(lk->cables, c, q, u);
}

/* Tension of cable c at span l (0 when slack). */
static double tension(const csi_lk_cables *cb, int64_t c, double l)
{
    double L = rest(cb, c);
    return l > L ? cb->ea[c] * (l - L) / L : 0.0;
}

void cs_linkage_cable_tensions(const cs_linkage *lk, const double *q, double *t)
{
    double u[3];
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) t[c] = tension(lk->cables, c, span(lk->cables, c, q, u));
}

double cs_linkage_cable_max_tension(const cs_linkage *lk, const double *q)
{
    double u[3], m = 0.0;
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) m = fmax(m, tension(lk->cables, c, span(lk->cables, c, q, u)));
    return m;
}

double cs_linkage_cable_energy(const cs_linkage *lk, const double *q) { return csi_lk_cables_q(lk, q, NULL, NULL); }

void cs_linkage_cable_length_gradient(const cs_linkage *lk, const double *q, double *gL)
{
    const csi_lk_cables *cb = lk->cables;
    double u[3];
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) {
        double l = span(cb, c, q, u), L = rest(cb, c);
        /* ∂/∂L of ½ (EA / L) (ℓ − L)² */
        gL[c] = l > L ? -cb->ea[c] * (l * l - L * L) / (2 * L * L) : 0.0;
    }
}

double cs_linkage_cable_shortening_force(const cs_linkage *lk, const double *q)
{
    const csi_lk_cables *cb = lk->cables;
    double u[3], f = 0;
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) {
        double l = span(cb, c, q, u), L = rest(cb, c);
        if (l > L) f += cb->ea[c] * (l * l - L * L) / (2 * L * L) * cb->lhat[c]; /* dL/ds = −L̂ */
    }
    return f;
}

void cs_linkage_cable_mixed(const cs_linkage *lk, const double *q, double *col)
{
    memset(col, 0, sizeof(double) * (size_t)lk->nvars);
    const csi_lk_cables *cb = lk->cables;
    double u[3];
    for (int64_t c = 0; c < cs_linkage_ncables(lk); ++c) {
        double l = span(cb, c, q, u), L = rest(cb, c);
        if (l < L) continue; /* slack; at ℓ = L the taut side (header note) */
        /* ∂g_b/∂s = ∂T/∂L (−L̂) u, ∂T/∂L = −EA ℓ / L² */
        double f = cb->ea[c] * l / (L * L) * cb->lhat[c];
        for (int k = 0; k < 2; ++k) {
            int64_t i = cb->at[2 * c + k];
            if (i >= 0)
                for (int a = 0; a < 3; ++a) col[i + a] += (k ? f : -f) * u[a];
        }
    }
}

double csi_lk_cables_q(const cs_linkage *lk, const double *q, double *g, cs_sparse *h)
{
    const csi_lk_cables *cb = lk->cables;
    if (!cb) return 0.0;
    double e = 0;
    for (int64_t c = 0; c < cb->n; ++c) {
        double u[3], l = span(cb, c, q, u), L = rest(cb, c);
        if (l < L) continue;
        double k = cb->ea[c] / L, t = k * (l - L);
        e += 0.5 * k * (l - L) * (l - L);
        const int64_t *at = cb->at + 2 * c;
        if (g)
            for (int side = 0; side < 2; ++side)
                if (at[side] >= 0) v3_axpy(g + at[side], side ? t : -t, u, g + at[side]);
        if (!h) continue;
        /* K = k u uᵀ + (T / ℓ)(I − u uᵀ) (taut side at ℓ = L, header note) */
        double K[3][3], tl = l > 0 ? t / l : 0.0;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) K[a][b] = (k - tl) * u[a] * u[b] + (a == b ? tl : 0.0);
        for (int side = 0; side < 2; ++side) {
            if (at[side] < 0) continue;
            for (int a = 0; a < 3; ++a)
                for (int b = a; b < 3; ++b) cs_sparse_add(h, at[side] + a, at[side] + b, K[a][b]);
        }
        if (at[0] >= 0 && at[1] >= 0)
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) cs_sparse_add(h, at[0] + a, at[1] + b, -K[a][b]);
    }
    return e;
}

int64_t csi_lk_cables_pairs(const cs_linkage *lk, int64_t *rows, int64_t *cols)
{
    const csi_lk_cables *cb = lk->cables;
    int64_t m = 0;
    for (int64_t c = 0; cb && c < cb->n; ++c) {
        const int64_t *at = cb->at + 2 * c;
        if (at[0] < 0 || at[1] < 0) continue; /* an anchored cable's blocks are a joint's or vertex's own */
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b, ++m)
                if (rows) rows[m] = at[0] + a, cols[m] = at[1] + b;
    }
    return m;
}

int64_t csi_lk_cables_snapshot_size(const cs_linkage *lk) { return lk->cables ? 1 : 0; }

double *csi_lk_cables_shortening_slot(cs_linkage *lk) { return lk->cables ? &lk->cables->s : NULL; }
