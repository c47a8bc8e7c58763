/* Length-preserving trial points for Newton's line search on a linkage (a retraction).
 *
 * Why: a Newton step moves rod vertices along straight lines. Where the step turns edges (the
 * soft bending and deployment modes), every edge grows by ½|δe⊥|²/ℓ, and the stiff stretching
 * energy turns that second-order error into the dominant part of the next gradient (measured on
 * nonuniform_linkage.obj: the Taylor residual g(x+d) − g(x) − H d is 99% stretching). Newton then
 * spends iterations undoing stretch it created itself.
 *
 * What: after x + αd, one Gauss-Newton projection restores every non-joint edge to its first-
 * order length ℓ + t·(e(x+αd) − e(x)), moving only vertex positions (free rod vertices and joint
 * positions p, which carry the joint-controlled vertices rigidly): c = −Jᵀ (J Jᵀ)⁻¹ r with J the
 * Jacobian of those edge lengths and r their excess. The correction is O(α²|d|²), so the path
 * x(α) still leaves x along d (the Armijo test stays valid) and Newton's local convergence is
 * kept (a retraction in the sense of Absil, Mahony & Sepulchre, Optimization Algorithms on Matrix
 * Manifolds, 2008, §4.1, applied to the soft directions only). J Jᵀ is sparse (edges sharing a
 * vertex or a joint) and is factored with CHOLMOD on a pattern analyzed once. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/vec3.h"
#include "linkage/linkage_internal.h"
#include "rod/rod_internal.h"

/* One constrained edge: its segment, rod edge, and the position blocks of its two vertices (the
 * q index of a free vertex's x, or of the controlling joint's p). */
typedef struct rt_edge {
    int64_t seg, edge, blk[2];
} rt_edge;

struct csi_lk_retract {
    int64_t ne;          /* constrained edges */
    rt_edge *e;
    int64_t npairs;      /* (edge, edge) products through a shared block: */
    int64_t *pa, *pb;    /* edges and sides (2 e + side) of each product */
    int64_t *ppos;       /* position in jj of each product */
    int64_t *pblk;       /* the shared block */
    cs_sparse *jj;       /* J Jᵀ */
    cs_cholesky *chol;
    double *t, *r, *y;   /* 3 ne unit tangents at the trial point, ne residuals, ne solution */
    double *x0, *x1;     /* rod state scratch (largest segment) */
};

void csi_lk_retract_destroy(csi_lk_retract **rt)
{
    if (!rt || !*rt) return;
    csi_lk_retract *p = *rt;
    cs_free(p->e), cs_free(p->pa), cs_free(p->pb), cs_free(p->ppos), cs_free(p->pblk);
    cs_sparse_destroy(&p->jj);
    cs_cholesky_destroy(&p->chol);
    cs_free(p->t), cs_free(p->r), cs_free(p->y), cs_free(p->x0), cs_free(p->x1);
    cs_free(p);
    *rt = NULL;
}

/* Block of rod vertex v of segment sg. */
static int64_t vertex_block(const csi_lk_segment *sg, int64_t v)
{
    if (sg->map[3 * v] >= 0) return sg->map[3 * v];
    return CS_JV_N * sg->joint[sg->ctrl[3 * v] / CS_JOINT_END_NX] + CS_JV_P;
}

static bool is_joint_edge(const csi_lk_segment *sg, int64_t i)
{
    for (int k = 0; k < 2; ++k)
        if (sg->joint[k] >= 0 && sg->end[k].edge == i) return true;
    return false;
}

typedef struct side {
    int64_t blk, code; /* block, 2 edge + side (0: start vertex, sign -1; 1: end vertex, sign +1) */
} side;

static int cmp_side(const void *a, const void *b)
{
    const side *x = a, *y = b;
    if (x->blk != y->blk) return x->blk < y->blk ? -1 : 1;
    return (x->code > y->code) - (x->code < y->code);
}

/* Edges, their sides sorted by block, and the products of sides sharing a block. */
static cs_status build_products(const cs_linkage *lk, csi_lk_retract *rt, cs_error *err)
{
    int64_t cap = 0;
    for (int64_t s = 0; s < lk->ns; ++s) cap += lk->segs[s].rod->ne;
    rt->e = cs_malloc(sizeof *rt->e * (size_t)(cap > 0 ? cap : 1));
    side *sd = cs_malloc(sizeof *sd * (size_t)(2 * cap > 0 ? 2 * cap : 1));
    if (!rt->e || !sd) {
        cs_free(sd);
        return cs_error_set(err, CS_ERR_NOMEM, "retraction: out of memory");
    }
    for (int64_t s = 0; s < lk->ns; ++s) {
        const csi_lk_segment *sg = &lk->segs[s];
        for (int64_t i = 0; i < sg->rod->ne; ++i) {
            if (is_joint_edge(sg, i)) continue;
            rt_edge *e = &rt->e[rt->ne];
            e->seg = s, e->edge = i, e->blk[0] = vertex_block(sg, i), e->blk[1] = vertex_block(sg, i + 1);
            for (int k = 0; k < 2; ++k) sd[2 * rt->ne + k] = (side){e->blk[k], 2 * rt->ne + k};
            rt->ne++;
        }
    }
    qsort(sd, (size_t)(2 * rt->ne), sizeof *sd, cmp_side);
    int64_t np = 0;
    for (int64_t a = 0, b; a < 2 * rt->ne; a = b) {
        for (b = a; b < 2 * rt->ne && sd[b].blk == sd[a].blk; ++b) {}
        np += (b - a) * (b - a + 1) / 2;
    }
    rt->pa = cs_malloc(sizeof(int64_t) * (size_t)(np > 0 ? np : 1));
    rt->pb = cs_malloc(sizeof(int64_t) * (size_t)(np > 0 ? np : 1));
    rt->pblk = cs_malloc(sizeof(int64_t) * (size_t)(np > 0 ? np : 1));
    rt->ppos = cs_malloc(sizeof(int64_t) * (size_t)(np > 0 ? np : 1));
    if (!rt->pa || !rt->pb || !rt->pblk || !rt->ppos) {
        cs_free(sd);
        return cs_error_set(err, CS_ERR_NOMEM, "retraction: out of memory");
    }
    for (int64_t a = 0, b; a < 2 * rt->ne; a = b) {
        for (b = a; b < 2 * rt->ne && sd[b].blk == sd[a].blk; ++b) {}
        for (int64_t u = a; u < b; ++u)
            for (int64_t v = u; v < b; ++v)
                rt->pa[rt->npairs] = sd[u].code, rt->pb[rt->npairs] = sd[v].code, rt->pblk[rt->npairs++] = sd[a].blk;
    }
    cs_free(sd);
    return CS_OK;
}

csi_lk_retract *csi_lk_retract_create(const cs_linkage *lk, cs_error *err)
{
    csi_lk_retract *rt = cs_calloc(1, sizeof *rt);
    if (!rt) {
        cs_error_set(err, CS_ERR_NOMEM, "retraction: out of memory");
        return NULL;
    }
    cs_status st = build_products(lk, rt, err);
    int64_t ne = rt->ne, nxmax = 1;
    for (int64_t s = 0; s < lk->ns; ++s) nxmax = lk->segs[s].nx > nxmax ? lk->segs[s].nx : nxmax;
    if (st == CS_OK && ne > 0) {
        int64_t *ri = cs_malloc(sizeof(int64_t) * (size_t)rt->npairs), *ci = cs_malloc(sizeof(int64_t) * (size_t)rt->npairs);
        if (ri && ci) {
            for (int64_t p = 0; p < rt->npairs; ++p) ri[p] = rt->pa[p] / 2, ci[p] = rt->pb[p] / 2;
            rt->jj = cs_sparse_create(ne, rt->npairs, ri, ci, err);
        }
        cs_free(ri), cs_free(ci);
        if (!rt->jj) st = err && err->status != CS_OK ? err->status : cs_error_set(err, CS_ERR_NOMEM, "retraction: out of memory");
    }
    if (st == CS_OK && ne > 0) {
        for (int64_t p = 0; p < rt->npairs; ++p) {
            int64_t i = rt->pa[p] / 2, k = rt->pb[p] / 2;
            rt->ppos[p] = cs_sparse_find(rt->jj, i < k ? i : k, i < k ? k : i);
        }
        cs_cholesky_def cd = cs_cholesky_def_default();
        rt->chol = cs_cholesky_create(&cd, err);
        st = rt->chol ? cs_cholesky_analyze(rt->chol, rt->jj, err) : CS_ERR_NOMEM;
    }
    rt->t = cs_malloc(sizeof(double) * (size_t)(3 * ne + 1));
    rt->r = cs_malloc(sizeof(double) * (size_t)(ne + 1));
    rt->y = cs_malloc(sizeof(double) * (size_t)(ne + 1));
    rt->x0 = cs_malloc(sizeof(double) * (size_t)nxmax);
    rt->x1 = cs_malloc(sizeof(double) * (size_t)nxmax);
    if (st == CS_OK && (!rt->t || !rt->r || !rt->y || !rt->x0 || !rt->x1))
        st = cs_error_set(err, CS_ERR_NOMEM, "retraction: out of memory");
    if (st != CS_OK) csi_lk_retract_destroy(&rt);
    return rt;
}

/* Residuals r_i = |e_i(x1)| − (ℓ_i + t_i·(e_i(x1) − e_i(x0))) and the unit tangents at x1. */
static bool residuals(cs_linkage *lk, csi_lk_retract *rt, const double *qp0, const double *qp1)
{
    int64_t cur = -1;
    for (int64_t i = 0; i < rt->ne; ++i) {
        const rt_edge *e = &rt->e[i];
        if (e->seg != cur) {
            cur = e->seg;
            if (!csi_lk_place(lk, qp0, cur, rt->x0) || !csi_lk_place(lk, qp1, cur, rt->x1)) return false;
        }
        double e0[3], e1[3];
        v3_sub(rt->x0 + 3 * (e->edge + 1), rt->x0 + 3 * e->edge, e0);
        v3_sub(rt->x1 + 3 * (e->edge + 1), rt->x1 + 3 * e->edge, e1);
        double l0 = v3_norm(e0), l1 = v3_norm(e1);
        if (!(l0 > 0) || !(l1 > 0)) return false;
        double de[3];
        v3_sub(e1, e0, de);
        rt->r[i] = l1 - (l0 + v3_dot(e0, de) / l0);
        v3_scale(e1, 1.0 / l1, rt->t + 3 * i);
    }
    return true;
}

/* Sign of side code (start vertex −1, end vertex +1). */
static double side_sign(int64_t code) { return (code & 1) ? 1.0 : -1.0; }

cs_status csi_lk_retract_apply(cs_linkage *lk, const double *q0, double *q1, cs_error *err)
{
    csi_lk_retract *rt = lk->retract;
    if (!rt || rt->ne == 0) return CS_OK;
    double *qp0 = lk->qp, *qp1 = lk->gp; /* scratch: plain states */
    csi_lk_to_plain(lk, q0, qp0);
    csi_lk_to_plain(lk, q1, qp1);
    if (!residuals(lk, rt, qp0, qp1)) return CS_OK; /* degenerate: leave the linear point to the line search */
    cs_sparse_zero(rt->jj);
    for (int64_t p = 0; p < rt->npairs; ++p) {
        const double *ta = rt->t + 3 * (rt->pa[p] / 2), *tb = rt->t + 3 * (rt->pb[p] / 2);
        const bool *fx = lk->fixed + rt->pblk[p];
        double dot = 0.0; /* over the block's free components: a fixed one is no column of J */
        for (int c = 0; c < 3; ++c) dot += fx[c] ? 0.0 : ta[c] * tb[c];
        rt->jj->values[rt->ppos[p]] += side_sign(rt->pa[p]) * side_sign(rt->pb[p]) * dot;
    }
    /* an edge between two fixed blocks has a zero row: the shift keeps the matrix definite and
     * its multiplier zero */
    cs_status st = cs_cholesky_factor(rt->chol, rt->jj, 1e-12, err);
    if (st == CS_NOT_POSDEF) return CS_OK;
    if (st == CS_OK) st = cs_cholesky_solve(rt->chol, rt->r, rt->y, err);
    if (st != CS_OK) return st;
    for (int64_t i = 0; i < rt->ne; ++i)
        for (int k = 0; k < 2; ++k) {
            int64_t b = rt->e[i].blk[k];
            double s = (k ? 1.0 : -1.0) * rt->y[i];
            for (int c = 0; c < 3; ++c)
                if (!lk->fixed[b + c]) q1[b + c] -= s * rt->t[3 * i + c];
        }
    return CS_OK;
}
