/* External loads and sliding supports of a linkage (include/cshell/linkage_loads.h): the forces
 * are gathered once, at set time, into generalized forces on every segment's rod vertices and on
 * the joint variables of q; linkage_model.c adds them to the energy, gradient and Hessian. The
 * sliding supports whose normal is not an axis give their joints' positions a chart in the
 * support's frame (design note), which linkage_model.c's cs_model and modes.c apply through the
 * csi_lk_chart_* functions here. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/linkage_loads.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"
#include "rod/axial_couple.h"
#include "rod/rod_internal.h"

struct csi_lk_loads {
    double lambda;       /* load factor */
    double *fx;          /* Σ_s 3 nv_s: forces on the rod vertices, segment by segment */
    int64_t *fx_off;     /* ns: offset of each segment's block */
    double *fq;          /* nvars: forces on p, couples on ω (current-mode indices) */
    int64_t abar;        /* index of ᾱ, -1 without hold torque */
    double hold_torque;
    int64_t nchart;      /* sliding supports with a normal off the axes: joints with a chart */
    int64_t *ch_at;      /* nchart: q index of each one's position p */
    double *ch_R;        /* 9 nchart: its frame R (row-major; cs_linkage_sliding_frame) */
    double *ch_q;        /* 2 nvars: plain points of the model's chart points (scratch) */
    int64_t nvc;         /* shares of the rod-vertex couples on free edges (header note) */
    int64_t *vc_at;      /* 3 nvc: q index of each edge's tail and head position and of its θ */
    csi_axial_couple *vc; /* nvc */
    double resultant[3];
};

cs_linkage_loads cs_linkage_loads_default(void)
{
    cs_linkage_loads l;
    memset(&l, 0, sizeof l);
    return l;
}

void csi_lk_loads_destroy(csi_lk_loads **l)
{
    if (!l || !*l) return;
    cs_free((*l)->fx), cs_free((*l)->fx_off), cs_free((*l)->fq);
    cs_free((*l)->ch_at), cs_free((*l)->ch_R), cs_free((*l)->ch_q), cs_free((*l)->vc_at), cs_free((*l)->vc);
    cs_free(*l);
    *l = NULL;
}

/* True when segment s's joint edge at end k is shared with the rod's next segment (its
 * stiffness and mass halved in both, src/linkage/linkage.c). */
static bool shared_joint_edge(const cs_linkage *lk, int64_t s, int k)
{
    const csi_lk_segment *sg = &lk->segs[s];
    int64_t j = sg->joint[k];
    if (j < 0) return false;
    for (int64_t t = 0; t < lk->ns; ++t)
        if (t != s && lk->segs[t].rod_index == sg->rod_index && (lk->segs[t].joint[0] == j || lk->segs[t].joint[1] == j))
            return true;
    return false;
}

/* The edges a vertex load's couple acts on (0 without a couple): the vertex's two, or the end edge
 * at an open rod's end (header note); the count. */
static int couple_edges(const cs_linkage *lk, const cs_linkage_vertex_load *a, int64_t edges[2])
{
    if (a->couple[0] == 0 && a->couple[1] == 0 && a->couple[2] == 0) return 0;
    const cs_rod *r = lk->segs[a->segment].rod;
    int n = 0;
    if (a->vertex > 0 || r->closed) edges[n++] = a->vertex > 0 ? a->vertex - 1 : r->ne - 1;
    if (a->vertex < r->ne) edges[n++] = a->vertex;
    return n;
}

int64_t cs_linkage_vertex_couple_edge(const cs_linkage *lk, int64_t segment, int64_t vertex)
{
    CS_ASSERT(segment >= 0 && segment < lk->ns && vertex >= 0 && vertex < cs_rod_nvertices(lk->segs[segment].rod));
    cs_linkage_vertex_load a = {segment, vertex, {0, 0, 0}, {1, 0, 0}};
    int64_t edges[2];
    const csi_lk_segment *sg = &lk->segs[segment];
    for (int e = 0, ne = couple_edges(lk, &a, edges); e < ne; ++e) {
        int64_t j = edges[e], h = csi_rod_edge_head(sg->rod, j);
        if (sg->map[3 * j] < 0 || sg->map[3 * h] < 0 || sg->map[cs_rod_theta_index(sg->rod, j)] < 0) return j;
    }
    return -1;
}

static bool chart_block(const csi_lk_loads *l, int64_t k, cs_sparse *h, bool apply);

static cs_status check_loads(const cs_linkage *lk, const cs_linkage_loads *L, cs_error *err)
{
    if (!cs_all_finite(L->gravity, 3) || !isfinite(L->hold_torque))
        return cs_error_set(err, CS_ERR_INVALID, "linkage loads: gravity or hold torque is not finite");
    if (L->hold_torque != 0 && cs_linkage_average_angle_index(lk) < 0)
        return cs_error_set(err, CS_ERR_INVALID, "linkage loads: a hold torque needs average-angle variables");
    if ((L->njoint < 0 || (L->njoint && !L->joint)) || (L->nvertex < 0 || (L->nvertex && !L->vertex)) ||
        (L->nrod < 0 || (L->nrod && !L->rod)) || (L->nsliding < 0 || (L->nsliding && !L->sliding)))
        return cs_error_set(err, CS_ERR_INVALID, "linkage loads: negative count or NULL array");
    for (int64_t k = 0; k < L->njoint; ++k) {
        const cs_linkage_joint_load *a = &L->joint[k];
        if (a->joint < 0 || a->joint >= lk->nj)
            return cs_error_set(err, CS_ERR_INVALID, "joint load %lld: joint %lld out of range (%lld joints)",
                                (long long)k, (long long)a->joint, (long long)lk->nj);
        if (!cs_all_finite(a->force, 3) || !cs_all_finite(a->couple, 3))
            return cs_error_set(err, CS_ERR_INVALID, "joint load %lld: not finite", (long long)k);
    }
    for (int64_t k = 0; k < L->nvertex; ++k) {
        const cs_linkage_vertex_load *a = &L->vertex[k];
        if (a->segment < 0 || a->segment >= lk->ns)
            return cs_error_set(err, CS_ERR_INVALID, "vertex load %lld: segment %lld out of range (%lld segments)",
                                (long long)k, (long long)a->segment, (long long)lk->ns);
        int64_t nv = cs_rod_nvertices(lk->segs[a->segment].rod);
        if (a->vertex < 0 || a->vertex >= nv)
            return cs_error_set(err, CS_ERR_INVALID, "vertex load %lld: vertex %lld out of range (%lld vertices)",
                                (long long)k, (long long)a->vertex, (long long)nv);
        if (!cs_all_finite(a->force, 3) || !cs_all_finite(a->couple, 3))
            return cs_error_set(err, CS_ERR_INVALID, "vertex load %lld: not finite", (long long)k);
        int64_t j = a->couple[0] != 0 || a->couple[1] != 0 || a->couple[2] != 0
                        ? cs_linkage_vertex_couple_edge(lk, a->segment, a->vertex)
                        : -1;
        if (j >= 0)
            return cs_error_set(err, CS_ERR_INVALID,
                                "vertex load %lld: a couple at vertex %lld of segment %lld: its edge %lld is on a "
                                "joint edge or touches one (a couple at a joint is a joint load)",
                                (long long)k, (long long)a->vertex, (long long)a->segment, (long long)j);
    }
    for (int64_t k = 0; k < L->nrod; ++k) {
        if (L->rod[k].rod < -1 || L->rod[k].rod >= lk->nrods)
            return cs_error_set(err, CS_ERR_INVALID, "rod load %lld: rod %lld out of range (%lld rods)", (long long)k,
                                (long long)L->rod[k].rod, (long long)lk->nrods);
        if (!cs_all_finite(L->rod[k].load, 3))
            return cs_error_set(err, CS_ERR_INVALID, "rod load %lld: not finite", (long long)k);
    }
    for (int64_t k = 0; k < L->nsliding; ++k) {
        const cs_linkage_sliding *a = &L->sliding[k];
        if (a->joint < 0 || a->joint >= lk->nj)
            return cs_error_set(err, CS_ERR_INVALID, "sliding support %lld: joint %lld out of range (%lld joints)",
                                (long long)k, (long long)a->joint, (long long)lk->nj);
        if (!cs_all_finite(a->normal, 3) || !(v3_norm(a->normal) > 0))
            return cs_error_set(err, CS_ERR_INVALID, "sliding support %lld: normal must be finite and non-zero",
                                (long long)k);
        /* a chart has one frame: a tilted plane is its joint's only one */
        for (int64_t m = 0; m < k; ++m)
            if (L->sliding[m].joint == a->joint &&
                (cs_linkage_sliding_axis(a->normal) < 0 || cs_linkage_sliding_axis(L->sliding[m].normal) < 0))
                return cs_error_set(err, CS_ERR_INVALID,
                                    "sliding support %lld: joint %lld already slides on a plane (sliding support "
                                    "%lld): a plane whose normal is not an axis must be its joint's only one",
                                    (long long)k, (long long)a->joint, (long long)m);
    }
    return CS_OK;
}

/* Vertex forces of segment s: self-weight m_v g and the distributed loads w l̄/2 per edge end. */
static void segment_forces(const cs_linkage *lk, const cs_linkage_loads *L, int64_t s, double *f, double *sum)
{
    const csi_lk_segment *sg = &lk->segs[s];
    const cs_rod *rod = sg->rod;
    int64_t nv = cs_rod_nvertices(rod), ne = nv - 1;
    for (int64_t v = 0; v < nv; ++v) {
        double m = csi_rod_vertex_mass(rod, v, false);
        v3_axpy(f + 3 * v, m, L->gravity, f + 3 * v);
    }
    const double *lb = cs_rod_rest_lengths(rod);
    double share0 = shared_joint_edge(lk, s, 0) ? 0.5 : 1.0, share1 = shared_joint_edge(lk, s, 1) ? 0.5 : 1.0;
    for (int64_t k = 0; k < L->nrod; ++k) {
        if (L->rod[k].rod >= 0 && L->rod[k].rod != sg->rod_index) continue;
        for (int64_t e = 0; e < ne; ++e) {
            double w = 0.5 * lb[e] * (e == 0 ? share0 : e == ne - 1 ? share1 : 1.0);
            v3_axpy(f + 3 * e, w, L->rod[k].load, f + 3 * e);
            v3_axpy(f + 3 * (e + 1), w, L->rod[k].load, f + 3 * (e + 1));
        }
    }
    for (int64_t k = 0; k < L->nvertex; ++k)
        if (L->vertex[k].segment == s) v3_axpy(f + 3 * L->vertex[k].vertex, 1, L->vertex[k].force, f + 3 * L->vertex[k].vertex);
    for (int64_t v = 0; v < nv; ++v) v3_axpy(sum, 1, f + 3 * v, sum);
}

static cs_status build_loads(cs_linkage *lk, const cs_linkage_loads *L, csi_lk_loads *l, cs_error *err)
{
    int64_t total = 0;
    l->fx_off = cs_malloc(sizeof(int64_t) * (size_t)lk->ns);
    for (int64_t s = 0; s < lk->ns && l->fx_off; ++s) l->fx_off[s] = total, total += 3 * cs_rod_nvertices(lk->segs[s].rod);
    l->fx = cs_calloc((size_t)total, sizeof(double));
    l->fq = cs_calloc((size_t)lk->nvars, sizeof(double));
    for (int64_t k = 0; k < L->nsliding; ++k) l->nchart += cs_linkage_sliding_axis(L->sliding[k].normal) < 0;
    if (l->nchart > 0) {
        l->ch_at = cs_malloc(sizeof(int64_t) * (size_t)l->nchart);
        l->ch_R = cs_malloc(sizeof(double) * 9 * (size_t)l->nchart);
        l->ch_q = cs_malloc(sizeof(double) * 2 * (size_t)lk->nvars);
    }
    int64_t nvc = 0, edges[2];
    for (int64_t k = 0; k < L->nvertex; ++k) nvc += couple_edges(lk, &L->vertex[k], edges);
    if (nvc > 0) {
        l->vc_at = cs_malloc(sizeof(int64_t) * 3 * (size_t)nvc);
        l->vc = cs_malloc(sizeof *l->vc * (size_t)nvc);
    }
    if (!l->fx_off || !l->fx || !l->fq || (l->nchart > 0 && (!l->ch_at || !l->ch_R || !l->ch_q)) ||
        (nvc > 0 && (!l->vc_at || !l->vc)))
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory setting linkage loads");
    for (int64_t k = 0; k < L->nvertex; ++k) {
        const csi_lk_segment *sg = &lk->segs[L->vertex[k].segment];
        int ne = couple_edges(lk, &L->vertex[k], edges);
        for (int e = 0; e < ne; ++e, ++l->nvc) {
            int64_t j = edges[e], h = csi_rod_edge_head(sg->rod, j), *at = l->vc_at + 3 * l->nvc;
            at[0] = sg->map[3 * j], at[1] = sg->map[3 * h], at[2] = sg->map[cs_rod_theta_index(sg->rod, j)];
            double t[3];
            v3_sub(lk->q + at[1], lk->q + at[0], t);
            v3_normalize(t);
            csi_axial_couple_init(&l->vc[l->nvc], ne == 2 ? 0.5 : 1.0, L->vertex[k].couple, t);
        }
    }
    l->lambda = 1;
    for (int64_t s = 0; s < lk->ns; ++s) segment_forces(lk, L, s, l->fx + l->fx_off[s], l->resultant);
    for (int64_t k = 0; k < L->njoint; ++k) {
        int64_t i = CS_JV_N * L->joint[k].joint;
        v3_axpy(l->fq + i + CS_JV_P, 1, L->joint[k].force, l->fq + i + CS_JV_P);
        v3_axpy(l->fq + i + CS_JV_OMEGA, 1, L->joint[k].couple, l->fq + i + CS_JV_OMEGA);
        v3_axpy(l->resultant, 1, L->joint[k].force, l->resultant);
    }
    l->abar = L->hold_torque != 0 ? cs_linkage_average_angle_index(lk) : -1;
    l->hold_torque = L->hold_torque;
    for (int64_t k = 0, c = 0; k < L->nsliding; ++k)
        if (cs_linkage_sliding_axis(L->sliding[k].normal) < 0) {
            l->ch_at[c] = CS_JV_N * L->sliding[k].joint + CS_JV_P;
            cs_linkage_sliding_frame(L->sliding[k].normal, l->ch_R + 9 * c++);
        }
    return CS_OK;
}

cs_status cs_linkage_set_loads(cs_linkage *lk, const cs_linkage_loads *loads, cs_error *err)
{
    if (!lk) return cs_error_set(err, CS_ERR_INVALID, "linkage loads: NULL linkage");
    if (loads) {
        cs_status st = check_loads(lk, loads, err);
        if (st != CS_OK) return st;
    }
    csi_lk_loads *l = NULL;
    if (loads) {
        l = cs_calloc(1, sizeof *l);
        if (!l) return cs_error_set(err, CS_ERR_NOMEM, "out of memory setting linkage loads");
        cs_status st = build_loads(lk, loads, l, err);
        for (int64_t k = 0; st == CS_OK && k < l->nchart; ++k)
            if (!chart_block(l, k, lk->pattern, false))
                st = cs_error_set(err, CS_ERR_INVALID, "linkage loads: the Hessian pattern does not couple joint %lld's "
                                  "position coordinates alike: no chart for its sliding plane",
                                  (long long)(l->ch_at[k] / CS_JV_N));
        if (st != CS_OK) {
            csi_lk_loads_destroy(&l);
            return st;
        }
    }
    csi_lk_loads_destroy(&lk->loads);
    lk->loads = l;
    lk->finite_known = false;
    return CS_OK;
}

cs_status cs_linkage_set_load_factor(cs_linkage *lk, double lambda, cs_error *err)
{
    if (!lk || !isfinite(lambda)) return cs_error_set(err, CS_ERR_INVALID, "load factor must be finite");
    if (!lk->loads) return cs_error_set(err, CS_ERR_INVALID, "load factor: the linkage has no loads");
    lk->loads->lambda = lambda;
    lk->finite_known = false;
    return CS_OK;
}

double cs_linkage_load_factor(const cs_linkage *lk) { return lk->loads ? lk->loads->lambda : 0.0; }

void cs_linkage_load_resultant(const cs_linkage *lk, double force[3])
{
    if (lk->loads) v3_copy(lk->loads->resultant, force);
    else force[0] = force[1] = force[2] = 0;
}

double csi_lk_loads_segment(const cs_linkage *lk, int64_t s, const double *x, double *g)
{
    const csi_lk_loads *l = lk->loads;
    if (!l || l->lambda == 0) return 0.0;
    const double *f = l->fx + l->fx_off[s];
    int64_t n = 3 * cs_rod_nvertices(lk->segs[s].rod);
    double e = 0;
    for (int64_t i = 0; i < n; ++i) {
        if (g) g[i] -= l->lambda * f[i];
        else e -= l->lambda * f[i] * x[i];
    }
    return e;
}

double csi_lk_loads_q(const cs_linkage *lk, const double *q, double *g, cs_sparse *h)
{
    const csi_lk_loads *l = lk->loads;
    if (!l) return 0.0;
    double e = 0;
    if (l->lambda != 0)
        for (int64_t j = 0; j < lk->nj; ++j)
            for (int64_t u = CS_JV_P; u < CS_JV_OMEGA + 3; ++u) {
                int64_t i = CS_JV_N * j + u;
                e -= l->lambda * l->fq[i] * q[i];
                if (g) g[i] -= l->lambda * l->fq[i];
            }
    if (l->abar >= 0) {
        e -= l->hold_torque * q[l->abar];
        if (g) g[l->abar] -= l->hold_torque;
    }
    for (int64_t k = 0; k < l->nvc && l->lambda != 0; ++k) {
        const csi_axial_couple *c = &l->vc[k];
        const int64_t *at = l->vc_at + 3 * k;
        double d[3], X, Y, H[9], ge[3];
        v3_sub(q + at[1], q + at[0], d);
        double phi = csi_axial_couple_angle(c, d, &X, &Y);
        if (c->mperp != 0 && !(X * X + Y * Y > 0)) return INFINITY; /* the edge along the couple's axis */
        e -= l->lambda * (c->mperp * phi + c->mpar * q[at[2]]);
        if (g) {
            csi_axial_couple_gradient(c, X, Y, ge);
            g[at[2]] -= l->lambda * c->mpar;
            v3_axpy(g + at[0], l->lambda, ge, g + at[0]);
            v3_axpy(g + at[1], -l->lambda, ge, g + at[1]);
        }
        if (!h || c->mperp == 0) continue;
        /* −λ ∂²(w|M⊥| φ)/∂e² on the tail and head blocks, its opposite between them */
        csi_axial_couple_hessian(c, X, Y, H);
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
                double v = -l->lambda * H[3 * a + b];
                if (b >= a) cs_sparse_add(h, at[0] + a, at[0] + b, v), cs_sparse_add(h, at[1] + a, at[1] + b, v);
                cs_sparse_add(h, at[0] + a, at[1] + b, -v);
            }
    }
    return e;
}

double cs_linkage_load_energy(cs_linkage *lk, const double *q)
{
    if (!lk->loads) return 0.0;
    csi_lk_to_plain(lk, q, lk->qp);
    double e = csi_lk_loads_q(lk, q, NULL, NULL);
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        if (!csi_lk_place(lk, lk->qp, s, sg->x)) return INFINITY;
        e += csi_lk_loads_segment(lk, s, sg->x, NULL);
    }
    return e;
}

int cs_linkage_sliding_axis(const double normal[3])
{
    int ax = -1, nonzero = 0;
    for (int c = 0; c < 3; ++c)
        if (normal[c] != 0) ax = c, ++nonzero;
    return nonzero == 1 && isfinite(normal[ax]) ? ax : -1;
}

/* The axis of normal's largest component (the first on ties). */
static int largest_axis(const double normal[3])
{
    int ax = 0;
    for (int c = 1; c < 3; ++c)
        if (fabs(normal[c]) > fabs(normal[ax])) ax = c;
    return ax;
}

void cs_linkage_sliding_frame(const double normal[3], double R[9])
{
    int ax = largest_axis(normal);
    double d[3], v[3], len = v3_norm(normal), s = normal[ax] < 0 ? -1.0 : 1.0, off = 0;
    for (int c = 0; c < 3; ++c) d[c] = s * normal[c] / len, off += c != ax ? d[c] * d[c] : 0;
    /* Householder's v = e_ax − d, its ax entry 1 − d_ax = |d⊥|² / (1 + d_ax) without cancellation:
     * R = I − 2 v vᵀ / vᵀv swaps e_ax and d (Golub & Van Loan, Matrix Computations, §5.1.2) */
    for (int c = 0; c < 3; ++c) v[c] = c == ax ? off / (1 + d[ax]) : -d[c];
    double vv = v3_dot(v, v);
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) R[3 * a + b] = (a == b ? 1.0 : 0.0) - (vv > 1e-200 ? 2 * v[a] * v[b] / vv : 0.0);
}

int cs_linkage_sliding_slot(const double normal[3], double direction[3])
{
    int ax = largest_axis(normal);
    if (direction) {
        double R[9];
        cs_linkage_sliding_frame(normal, R);
        for (int c = 0; c < 3; ++c) direction[c] = R[3 * c + ax];
    }
    return ax;
}

/* ---------------------------------------------------------------------------------- */
/* The charts of the tilted sliding supports (design note): at the accepted state o, a charted
 * joint's position variables x_p give p = o_p + R (x_p − o_p); a linear change of variables
 * q = o + T (x − o) with T the identity but for these orthogonal 3 x 3 blocks, so that
 * g_x = Tᵀ g_q and H_x = Tᵀ H_q T. */

double *csi_lk_chart_scratch(const cs_linkage *lk, int k)
{
    const csi_lk_loads *l = lk->loads;
    return l && l->nchart > 0 ? l->ch_q + (size_t)k * (size_t)lk->nvars : NULL;
}

/* v_p ← R v_p (transpose: Rᵀ v_p) on every charted joint position of v, around o (NULL: none). */
static void rotate_blocks(const cs_linkage *lk, const double *o, const double *in, double *out, bool transpose)
{
    const csi_lk_loads *l = lk->loads;
    for (int64_t k = 0; l && k < l->nchart; ++k) {
        const double *R = l->ch_R + 9 * k;
        int64_t at = l->ch_at[k];
        double d[3];
        for (int c = 0; c < 3; ++c) d[c] = in[at + c] - (o ? o[at + c] : 0.0);
        for (int a = 0; a < 3; ++a) {
            double r = 0;
            for (int b = 0; b < 3; ++b) r += (transpose ? R[3 * b + a] : R[3 * a + b]) * d[b];
            out[at + a] = (o ? o[at + a] : 0.0) + r;
        }
    }
}

void csi_lk_chart_to_plain(const cs_linkage *lk, const double *x, double *q)
{
    if (q != x) memcpy(q, x, sizeof(double) * (size_t)lk->nvars);
    rotate_blocks(lk, lk->q, x, q, false);
}

void csi_lk_chart_from_plain(const cs_linkage *lk, const double *q, double *x)
{
    if (q != x) memcpy(x, q, sizeof(double) * (size_t)lk->nvars);
    rotate_blocks(lk, lk->q, q, x, true);
}

void csi_lk_chart_gradient(const cs_linkage *lk, double *g) { rotate_blocks(lk, NULL, g, g, true); }

void csi_lk_chart_vector(const cs_linkage *lk, double *v) { rotate_blocks(lk, NULL, v, v, false); }

/* v ← Rᵀ v for the entries at pos[3]. */
static void rotate_entries(const double *R, const int64_t pos[3], double *values)
{
    double v[3] = {values[pos[0]], values[pos[1]], values[pos[2]]};
    for (int a = 0; a < 3; ++a) values[pos[a]] = R[a] * v[0] + R[3 + a] * v[1] + R[6 + a] * v[2];
}

/* Every entry coupling charted joint k's position to a variable outside it has its two partners
 * in h's pattern (a joint's position coordinates share their rows and columns), or returns false. */
static bool chart_block(const csi_lk_loads *l, int64_t k, cs_sparse *h, bool apply)
{
    const double *R = l->ch_R + 9 * k;
    int64_t i0 = l->ch_at[k], pos[3];
    for (int64_t c = 0; c < h->n; ++c) {
        if (c >= i0 && c < i0 + 3) continue;
        for (int a = 0; a < 3; ++a) pos[a] = cs_sparse_find(h, i0 + a, c);
        if (pos[0] < 0 && pos[1] < 0 && pos[2] < 0) continue;
        if (pos[0] < 0 || pos[1] < 0 || pos[2] < 0) return false;
        if (apply) rotate_entries(R, pos, h->values);
    }
    int64_t dp[3][3];
    double X[3][3], Y[3][3];
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            if ((dp[a][b] = cs_sparse_find(h, i0 + a, i0 + b)) < 0) return false;
            X[a][b] = h->values[dp[a][b]];
        }
    if (!apply) return true;
    for (int a = 0; a < 3; ++a) /* Y = Rᵀ X R, then its upper triangle */
        for (int b = 0; b < 3; ++b) {
            double y = 0;
            for (int c = 0; c < 3; ++c)
                for (int d = 0; d < 3; ++d) y += R[3 * c + a] * X[c][d] * R[3 * d + b];
            Y[a][b] = y;
        }
    for (int a = 0; a < 3; ++a)
        for (int b = a; b < 3; ++b) h->values[dp[a][b]] = 0.5 * (Y[a][b] + Y[b][a]);
    return true;
}

void csi_lk_chart_hessian(const cs_linkage *lk, cs_sparse *h)
{
    const csi_lk_loads *l = lk->loads;
    /* the blocks' transforms commute (disjoint rows and columns): one after the other */
    for (int64_t k = 0; l && k < l->nchart; ++k) {
        bool ok = chart_block(l, k, h, true);
        CS_ASSERT(ok); /* checked on the pattern when the loads were set */
    }
}

cs_status cs_linkage_support_mask(const cs_linkage *lk, int64_t nsupports, const cs_linkage_support *supports,
                                  cs_deployment_hold hold, bool *fixed, cs_error *err)
{
    if (!lk || !fixed || (nsupports > 0 && !supports))
        return cs_error_set(err, CS_ERR_INVALID, "support mask: NULL argument");
    if (hold == CS_HOLD_TORQUE && lk->nact == 0)
        return cs_error_set(err, CS_ERR_INVALID, "support mask: a torque hold needs average-angle variables");
    memset(fixed, 0, sizeof(bool) * (size_t)lk->nvars);
    for (int64_t j = 0; j < lk->nj && hold == CS_HOLD_LOCKED; ++j) fixed[CS_JV_N * j + CS_JV_ALPHA] = true;
    for (int64_t k = 0; k < nsupports; ++k) {
        int64_t j = supports[k].joint;
        if (j < 0 || j >= lk->nj)
            return cs_error_set(err, CS_ERR_INVALID, "support %lld: joint %lld out of range (%lld joints)", (long long)k,
                                (long long)j, (long long)lk->nj);
        if (supports[k].kind == CS_SUPPORT_SLIDING) {
            const double *n = supports[k].normal;
            if (!cs_all_finite(n, 3) || !(fabs(n[0]) + fabs(n[1]) + fabs(n[2]) > 0))
                return cs_error_set(err, CS_ERR_INVALID, "support %lld: a sliding support's normal must be finite and "
                                    "non-zero", (long long)k);
            bool tilted = cs_linkage_sliding_axis(n) < 0;
            for (int64_t m = 0; m < nsupports && tilted; ++m)
                if (m != k && supports[m].joint == j)
                    return cs_error_set(err, CS_ERR_INVALID, "support %lld: joint %lld has another support (%lld): a "
                                        "sliding plane whose normal is not an axis must be its joint's only support",
                                        (long long)k, (long long)j, (long long)m);
            /* the slot of the normal's largest component: the coordinate itself for an axis normal,
             * else the normal's coordinate in the joint's chart (design note) */
            fixed[CS_JV_N * j + CS_JV_P + cs_linkage_sliding_slot(n, NULL)] = true;
            continue;
        }
        for (int c = 0; c < 3; ++c) fixed[CS_JV_N * j + CS_JV_P + c] = true;
        if (supports[k].kind == CS_SUPPORT_FIXED)
            for (int c = 0; c < 3; ++c) fixed[CS_JV_N * j + CS_JV_OMEGA + c] = true;
    }
    return CS_OK;
}
