/* The C-shell design of a drawn curve network: curves joined end to end, joints at the
 * crossings, free ends, two families, offsets fitted to the drawn shape (design note in
 * include/cshell/drawing.h). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/drawing.h"
#include "geom/graph.h"

void cs_drawing_design_free(cs_drawing_design *g)
{
    if (!g) return;
    for (int64_t c = 0; c < g->ncurves && g->curves; ++c) cs_free((void *)g->curves[c].nodes);
    cs_free(g->xy), cs_free(g->curves), cs_free(g->offsets), cs_free(g->family);
    memset(g, 0, sizeof *g);
}

typedef struct nw_curve {
    double *xy, *s; /* points, arc lengths */
    int64_t n;
    const char *what;
} nw_curve;

typedef struct nw_joint {
    int64_t c[2];   /* curves */
    double s[2];    /* arc lengths on them */
    double p[2];    /* position */
    double dist;    /* gap between the curves there (0: a crossing) */
    int64_t node;
} nw_joint;

typedef struct nw {
    nw_curve *cv;
    int64_t nc;
    nw_joint *j;
    int64_t nj, jcap;
    double tol;
} nw;

static void nw_free(nw *w)
{
    for (int64_t c = 0; c < w->nc; ++c) cs_free(w->cv[c].xy), cs_free(w->cv[c].s);
    cs_free(w->cv), cs_free(w->j);
}

static bool nw_arclength(nw_curve *c)
{
    cs_free(c->s);
    c->s = cs_malloc(sizeof(double) * (size_t)c->n);
    if (!c->s) return false;
    c->s[0] = 0;
    for (int64_t i = 1; i < c->n; ++i)
        c->s[i] = c->s[i - 1] + hypot(c->xy[2 * i] - c->xy[2 * i - 2], c->xy[2 * i + 1] - c->xy[2 * i - 1]);
    return true;
}

/* Unit direction leaving the curve at its end e (0 start, 1 end). */
static void nw_end_dir(const nw_curve *c, int e, double *d)
{
    const double *a = e ? c->xy + 2 * (c->n - 1) : c->xy, *b = e ? c->xy + 2 * (c->n - 2) : c->xy + 2;
    double l = hypot(a[0] - b[0], a[1] - b[1]);
    d[0] = (a[0] - b[0]) / l, d[1] = (a[1] - b[1]) / l;
}

/* Join curves whose ends meet, two at a point, going on straight (turning less than 20 degrees);
 * a curve whose own two ends meet is closed: an error. */
static cs_status nw_join(nw *w, cs_error *err)
{
    for (bool again = true; again;) { /* passes until no curve joins another */
        again = false;
        for (int64_t a = 0; a < w->nc; ++a)
            for (int ea = 0; ea < 2; ++ea) {
                const double *pa = ea ? w->cv[a].xy + 2 * (w->cv[a].n - 1) : w->cv[a].xy;
                int64_t hit = -1, nhit = 0;
                int he = 0;
                for (int64_t b = 0; b < w->nc && nhit < 2; ++b)
                    for (int eb = 0; eb < 2; ++eb) {
                        if (b == a && eb == ea) continue;
                        const double *pb = eb ? w->cv[b].xy + 2 * (w->cv[b].n - 1) : w->cv[b].xy;
                        if (hypot(pa[0] - pb[0], pa[1] - pb[1]) <= w->tol) hit = b, he = eb, ++nhit;
                    }
                if (nhit != 1) continue;
                if (hit == a)
                    return cs_error_set(err, CS_ERR_INVALID, "curve %" PRId64 " (%s) is closed: a beam needs two ends "
                                        "(leave a gap where it is cut)", a, w->cv[a].what);
                double da[2], db[2];
                nw_end_dir(&w->cv[a], ea, da), nw_end_dir(&w->cv[hit], he, db);
                if (-(da[0] * db[0] + da[1] * db[1]) < cos(20 * CS_PI / 180)) continue; /* a corner: a joint */
                /* a's points so that it ends at the meeting point, then hit's from there */
                nw_curve *A = &w->cv[a], *B = &w->cv[hit];
                double *xy = cs_malloc(sizeof(double) * 2 * (size_t)(A->n + B->n - 1));
                if (!xy) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
                for (int64_t i = 0; i < A->n; ++i) {
                    int64_t k = ea ? i : A->n - 1 - i;
                    xy[2 * i] = A->xy[2 * k], xy[2 * i + 1] = A->xy[2 * k + 1];
                }
                for (int64_t i = 1; i < B->n; ++i) {
                    int64_t k = he ? B->n - 1 - i : i;
                    xy[2 * (A->n - 1 + i)] = B->xy[2 * k], xy[2 * (A->n - 1 + i) + 1] = B->xy[2 * k + 1];
                }
                cs_free(A->xy), A->xy = xy, A->n += B->n - 1;
                cs_free(B->xy), cs_free(B->s);
                w->cv[hit] = w->cv[--w->nc];
                if (a == w->nc) a = hit; /* a was the last one: it moved */
                ea = -1, again = true;   /* a's ends again (its joined end is now at 1) */
            }
    }
    for (int64_t c = 0; c < w->nc; ++c)
        if (!nw_arclength(&w->cv[c])) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    return CS_OK;
}

static double nw_orient(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Closest points of segments ab and cd: parameters t, u in [0, 1] and their distance. */
static double nw_seg_seg(const double *a, const double *b, const double *c, const double *d, double *t, double *u)
{
    double o1 = nw_orient(a, b, c), o2 = nw_orient(a, b, d), o3 = nw_orient(c, d, a), o4 = nw_orient(c, d, b);
    if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) {
        *t = o3 / (o3 - o4), *u = o1 / (o1 - o2);
        return 0;
    }
    double best = INFINITY;
    const double *P[4] = {a, b, c, d};
    for (int k = 0; k < 4; ++k) { /* an end of one to the other segment */
        const double *p = P[k], *q0 = k < 2 ? c : a, *q1 = k < 2 ? d : b;
        double ex = q1[0] - q0[0], ey = q1[1] - q0[1], l2 = ex * ex + ey * ey;
        double v = l2 > 0 ? ((p[0] - q0[0]) * ex + (p[1] - q0[1]) * ey) / l2 : 0;
        v = fmax(0, fmin(1, v));
        double dd = hypot(q0[0] + v * ex - p[0], q0[1] + v * ey - p[1]);
        if (dd < best) {
            best = dd;
            if (k < 2) *t = (double)k, *u = v;
            else *u = (double)(k - 2), *t = v;
        }
    }
    return best;
}

static cs_status nw_add_joint(nw *w, const nw_joint *j, cs_error *err)
{
    for (int64_t k = 0; k < w->nj; ++k) { /* the same meeting (the segments around a crossing) */
        nw_joint *o = &w->j[k];
        if (o->c[0] == j->c[0] && o->c[1] == j->c[1] && hypot(o->p[0] - j->p[0], o->p[1] - j->p[1]) <= 4 * w->tol) {
            if (j->dist < o->dist) *o = *j;
            return CS_OK;
        }
    }
    if (w->nj == w->jcap) {
        int64_t cap = w->jcap ? 2 * w->jcap : 64;
        nw_joint *m = cs_realloc(w->j, sizeof *m * (size_t)cap);
        if (!m) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        w->j = m, w->jcap = cap;
    }
    w->j[w->nj++] = *j;
    return CS_OK;
}

/* Bounding boxes of the curves' segments in chunks of NW_CHUNK, grown by tol. */
#define NW_CHUNK 32

static double *nw_boxes(const nw *w, int64_t *first)
{
    int64_t n = 0;
    for (int64_t c = 0; c < w->nc; ++c) first[c] = n, n += (w->cv[c].n - 1 + NW_CHUNK - 1) / NW_CHUNK;
    first[w->nc] = n;
    double *box = cs_malloc(sizeof(double) * 4 * (size_t)(n ? n : 1));
    if (!box) return NULL;
    for (int64_t c = 0; c < w->nc; ++c)
        for (int64_t k = first[c]; k < first[c + 1]; ++k) {
            double *b = box + 4 * k;
            b[0] = b[1] = INFINITY, b[2] = b[3] = -INFINITY;
            int64_t i0 = (k - first[c]) * NW_CHUNK, i1 = i0 + NW_CHUNK < w->cv[c].n - 1 ? i0 + NW_CHUNK : w->cv[c].n - 1;
            for (int64_t i = i0; i <= i1; ++i) {
                const double *p = w->cv[c].xy + 2 * i;
                b[0] = fmin(b[0], p[0] - w->tol), b[1] = fmin(b[1], p[1] - w->tol);
                b[2] = fmax(b[2], p[0] + w->tol), b[3] = fmax(b[3], p[1] + w->tol);
            }
        }
    return box;
}

/* Every meeting of two curves within tol (crossings, an end on another curve). */
static cs_status nw_crossings(nw *w, cs_error *err)
{
    int64_t *first = cs_malloc(sizeof(int64_t) * (size_t)(w->nc + 1));
    double *box = first ? nw_boxes(w, first) : NULL;
    cs_status st = box ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t a = 0; a < w->nc && st == CS_OK; ++a)
        for (int64_t b = a + 1; b < w->nc && st == CS_OK; ++b)
            for (int64_t ka = first[a]; ka < first[a + 1] && st == CS_OK; ++ka)
                for (int64_t kb = first[b]; kb < first[b + 1] && st == CS_OK; ++kb) {
                    const double *p1 = box + 4 * ka, *p2 = box + 4 * kb;
                    if (p1[0] > p2[2] || p2[0] > p1[2] || p1[1] > p2[3] || p2[1] > p1[3]) continue;
                    const nw_curve *A = &w->cv[a], *B = &w->cv[b];
                    int64_t ia = (ka - first[a]) * NW_CHUNK, ib = (kb - first[b]) * NW_CHUNK;
                    for (int64_t i = ia; i < ia + NW_CHUNK && i + 1 < A->n && st == CS_OK; ++i) {
                        const double *p = A->xy + 2 * i, *q = p + 2;
                        double x0 = fmin(p[0], q[0]) - w->tol, x1 = fmax(p[0], q[0]) + w->tol;
                        double y0 = fmin(p[1], q[1]) - w->tol, y1 = fmax(p[1], q[1]) + w->tol;
                        for (int64_t k = ib; k < ib + NW_CHUNK && k + 1 < B->n && st == CS_OK; ++k) {
                            const double *r = B->xy + 2 * k, *s = r + 2;
                            if (fmax(r[0], s[0]) < x0 || fmin(r[0], s[0]) > x1 || fmax(r[1], s[1]) < y0 ||
                                fmin(r[1], s[1]) > y1)
                                continue;
                            double t = 0, u = 0, d = nw_seg_seg(p, q, r, s, &t, &u);
                            if (d > w->tol) continue;
                            nw_joint j = {{a, b},
                                          {A->s[i] + t * (A->s[i + 1] - A->s[i]), B->s[k] + u * (B->s[k + 1] - B->s[k])},
                                          {0.5 * (p[0] + t * (q[0] - p[0]) + r[0] + u * (s[0] - r[0])),
                                           0.5 * (p[1] + t * (q[1] - p[1]) + r[1] + u * (s[1] - r[1]))},
                                          d, -1};
                            st = nw_add_joint(w, &j, err);
                        }
                    }
                }
    cs_free(first), cs_free(box);
    for (int64_t a = 0; a < w->nj && st == CS_OK; ++a)
        for (int64_t b = a + 1; b < w->nj; ++b)
            if (hypot(w->j[a].p[0] - w->j[b].p[0], w->j[a].p[1] - w->j[b].p[1]) <= 4 * w->tol) {
                int64_t c = w->j[a].c[0] == w->j[b].c[0] || w->j[a].c[0] == w->j[b].c[1] ? w->j[a].c[1] : w->j[a].c[0];
                return cs_error_set(err, CS_ERR_INVALID, "curve %" PRId64 " (%s): more than two curves meet at (%.6g, %.6g) "
                                    "mm: a joint joins exactly two beams", c, w->cv[c].what, 1e3 * w->j[a].p[0],
                                    1e3 * w->j[a].p[1]);
            }
    return st;
}

typedef struct nw_on {
    double s;
    int64_t joint;
} nw_on;

static int nw_by_s(const void *a, const void *b)
{
    const nw_on *p = a, *q = b;
    return p->s < q->s ? -1 : p->s > q->s;
}

/* Point at arc length at on curve c. */
static void nw_at(const nw_curve *c, double at, double *p)
{
    int64_t i = 0;
    while (i + 2 < c->n && c->s[i + 1] < at) ++i;
    double u = c->s[i + 1] > c->s[i] ? (at - c->s[i]) / (c->s[i + 1] - c->s[i]) : 0;
    u = fmax(0, fmin(1, u));
    p[0] = c->xy[2 * i] + u * (c->xy[2 * i + 2] - c->xy[2 * i]), p[1] = c->xy[2 * i + 1] + u * (c->xy[2 * i + 3] - c->xy[2 * i + 1]);
}

/* Nodes, curves and offsets from the joints (w->j) of the curves. */
static cs_status nw_design(nw *w, int64_t k, cs_drawing_design *g, cs_error *err)
{
    g->ncurves = w->nc, g->control_points = k, g->njoints = w->nj;
    g->xy = cs_malloc(sizeof(double) * 2 * (size_t)(w->nj + 2 * w->nc));
    g->curves = cs_calloc((size_t)w->nc, sizeof *g->curves);
    g->family = cs_calloc((size_t)w->nc, sizeof *g->family);
    nw_on *on = cs_malloc(sizeof *on * (size_t)(w->nj + 1));
    int64_t nseg = 0;
    if (!g->xy || !g->curves || !g->family || !on) {
        cs_free(on);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int64_t j = 0; j < w->nj; ++j) w->j[j].node = j, g->xy[2 * j] = w->j[j].p[0], g->xy[2 * j + 1] = w->j[j].p[1];
    g->nnodes = w->nj;
    cs_status st = CS_OK;
    int64_t *nodes_of = NULL;
    double **ss = cs_calloc((size_t)w->nc, sizeof *ss);
    if (!ss) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t c = 0; c < w->nc && st == CS_OK; ++c) {
        const nw_curve *cv = &w->cv[c];
        int64_t m = 0;
        for (int64_t j = 0; j < w->nj; ++j)
            for (int e = 0; e < 2; ++e)
                if (w->j[j].c[e] == c) on[m++] = (nw_on){w->j[j].s[e], j};
        if (m == 0) {
            st = cs_error_set(err, CS_ERR_INVALID, "curve %" PRId64 " (%s) crosses no other curve", c, cv->what);
            break;
        }
        qsort(on, (size_t)m, sizeof *on, nw_by_s);
        double L = cv->s[cv->n - 1];
        bool free0 = on[0].s > w->tol, free1 = on[m - 1].s < L - w->tol;
        int64_t n = m + free0 + free1;
        nodes_of = cs_malloc(sizeof(int64_t) * (size_t)n);
        ss[c] = cs_malloc(sizeof(double) * (size_t)n);
        if (!nodes_of || !ss[c]) {
            cs_free(nodes_of);
            st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
            break;
        }
        int64_t t = 0;
        if (free0) g->xy[2 * g->nnodes] = cv->xy[0], g->xy[2 * g->nnodes + 1] = cv->xy[1], ss[c][t] = 0, nodes_of[t++] = g->nnodes++;
        for (int64_t i = 0; i < m; ++i) ss[c][t] = on[i].s, nodes_of[t++] = on[i].joint;
        if (free1) {
            g->xy[2 * g->nnodes] = cv->xy[2 * cv->n - 2], g->xy[2 * g->nnodes + 1] = cv->xy[2 * cv->n - 1];
            ss[c][t] = L, nodes_of[t++] = g->nnodes++;
        }
        for (int64_t i = 1; i < n; ++i)
            if (!(ss[c][i] - ss[c][i - 1] > w->tol)) {
                double p[2];
                nw_at(cv, ss[c][i], p);
                cs_free(nodes_of);
                st = cs_error_set(err, CS_ERR_INVALID, "curve %" PRId64 " (%s): two joints closer than the tolerance "
                                  "near (%.6g, %.6g) mm", c, cv->what, 1e3 * p[0], 1e3 * p[1]);
                break;
            }
        if (st != CS_OK) break;
        g->curves[c].nodes = nodes_of, g->curves[c].nnodes = n;
        nodes_of = NULL;
        nseg += n - 1;
    }
    if (st == CS_OK) {
        g->offsets = cs_calloc((size_t)(k * nseg + 1), sizeof *g->offsets);
        if (!g->offsets) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int64_t c = 0, o = 0; c < w->nc && st == CS_OK; ++c) /* offsets: the drawn point at i/(k+1) of the arc */
        for (int64_t i = 0; i + 1 < g->curves[c].nnodes; ++i) {
            const double *a = g->xy + 2 * g->curves[c].nodes[i], *b = g->xy + 2 * g->curves[c].nodes[i + 1];
            double ex = b[0] - a[0], ey = b[1] - a[1], l = hypot(ex, ey), n[2] = {-ey / l, ex / l};
            for (int64_t q = 1; q <= k; ++q, ++o) {
                double f = (double)q / (double)(k + 1), p[2];
                nw_at(&w->cv[c], ss[c][i] + f * (ss[c][i + 1] - ss[c][i]), p);
                g->offsets[o] = (p[0] - a[0] - f * ex) * n[0] + (p[1] - a[1] - f * ey) * n[1];
            }
        }
    for (int64_t c = 0; c < w->nc && ss; ++c) cs_free(ss[c]);
    cs_free(ss), cs_free(on);
    if (st != CS_OK) return st;
    /* families: two-colour the curves through the joints */
    int64_t *len = cs_malloc(sizeof(int64_t) * (size_t)w->nc), *owner = cs_malloc(sizeof(int64_t) * 2 * (size_t)g->nnodes);
    const int64_t **seq = cs_malloc(sizeof *seq * (size_t)w->nc);
    if (!len || !owner || !seq) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    csi_graph_conflict conflict;
    if (st == CS_OK) {
        for (int64_t t = 0; t < 2 * g->nnodes; ++t) owner[t] = -1;
        for (int64_t j = 0; j < w->nj; ++j) owner[2 * j] = w->j[j].c[0], owner[2 * j + 1] = w->j[j].c[1];
        for (int64_t c = 0; c < w->nc; ++c) len[c] = g->curves[c].nnodes, seq[c] = g->curves[c].nodes;
        st = csi_graph_two_colour_sequences(w->nc, len, seq, owner, g->family, &conflict);
        if (st == CS_ERR_INVALID) {
            const nw_joint *j = &w->j[conflict.label];
            st = cs_error_set(err, CS_ERR_INVALID, "curve %" PRId64 " (%s) crosses curve %" PRId64 " (%s) at (%.6g, %.6g) "
                              "mm, but an odd cycle of crossings puts them in the same family: the curves are not two "
                              "families", conflict.v, w->cv[conflict.v].what, conflict.u, w->cv[conflict.u].what,
                              1e3 * j->p[0], 1e3 * j->p[1]);
        } else if (st != CS_OK) {
            st = cs_error_set(err, st, "out of memory");
        }
    }
    cs_free(len), cs_free(owner), cs_free((void *)seq);
    return st;
}

cs_status cs_drawing_to_design(const cs_drawing *d, double tol, int64_t k, cs_drawing_design *out, cs_error *err)
{
    cs_error scratch; /* err may be NULL */
    if (!err) err = &scratch;
    memset(out, 0, sizeof *out);
    if (!d || !(tol > 0) || !isfinite(tol) || k < 1)
        return cs_error_set(err, CS_ERR_INVALID, "import: the tolerance must be > 0 and k >= 1");
    nw w = {cs_calloc((size_t)(d->ncurves ? d->ncurves : 1), sizeof(nw_curve)), d->ncurves, NULL, 0, 0, tol};
    cs_status st = w.cv ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t c = 0; c < d->ncurves && st == CS_OK; ++c) {
        w.cv[c].n = d->curves[c].npoints, w.cv[c].what = d->curves[c].what;
        w.cv[c].xy = cs_malloc(sizeof(double) * 2 * (size_t)w.cv[c].n);
        if (!w.cv[c].xy || w.cv[c].n < 2) st = cs_error_set(err, w.cv[c].xy ? CS_ERR_INVALID : CS_ERR_NOMEM,
                                                            w.cv[c].xy ? "curve %" PRId64 " has one point" : "out of memory", c);
        else memcpy(w.cv[c].xy, d->curves[c].xy, sizeof(double) * 2 * (size_t)w.cv[c].n);
    }
    if (st == CS_OK && d->ncurves < 2) st = cs_error_set(err, CS_ERR_INVALID, "import: a network needs two curves or more");
    if (st == CS_OK) st = nw_join(&w, err);
    if (st == CS_OK) st = nw_crossings(&w, err);
    if (st == CS_OK) st = nw_design(&w, k, out, err);
    nw_free(&w);
    if (st != CS_OK) cs_drawing_design_free(out);
    return st;
}
