/* The design's rest map q ↦ r = (rest parameters of every linkage segment rod, flat joint
 * positions) and its hand-written JVP / VJP (see include/cshell/design.h, "Rest map").
 *
 * Forward. cs_design_to_linkage_def gives the polylines P (and the topology); from there this file
 * follows cs_linkage_create (src/linkage/linkage.c: rest_curves, rest_joint_edges, sample_segment,
 * build_segment_rod) and the rod's rest quantities (src/rod/rod.c: rest lengths, stencil
 * curvature in the rest material frames) operation by operation, specialised to z = 0 and +z
 * joint normals; the test design_rest_matches_linkage pins the two together.
 *   R_s      rest curve of segment s: P_s with its end points replaced by the nodes' positions;
 *            edge lengths l_i, prefix arc lengths S_k = Σ_{i<k} l_i, L = S_{m-1}.
 *   eval     γ(s) = R_k + f (R_{k+1} - R_k), f = (s - S_k)/l_k (interval k held fixed, f clamped
 *            to [0, 1] as polyline_eval does; a clamped f has zero derivative).
 *   joint edge (joint j, rod through it; arriving segment A and/or leaving segment B):
 *            ℓ = min_e L_e/(N - 1 + ½ free_e); hi = γ_B(ℓ/2), lo = γ_A(L_A - ℓ/2) (the missing
 *            one mirrored through p), then centred: lo' = p - (hi - lo)/2, hi' = p + (hi - lo)/2.
 *            min(): the active branch is differentiated (ties go to A); r is only piecewise
 *            smooth in q, with a kink where the two natural edge lengths cross.
 *   vertices v_0..v_N of a segment: the joint edge (lo', hi') at a joint end (with
 *            s_a = ½|hi' - lo'|, resp. s_b = L - ½|hi' - lo'|), the node at a free end (s_a = 0,
 *            s_b = L), inner vertices γ(s_a + (k - i_a)(s_b - s_a)/(i_b - i_a)).
 *   rod      l̄_j = |v_{j+1} - v_j|; κ̄_i = (2 (t^{i-1} × t^i)·ẑ / (1 + t^{i-1}·t^i), 0) =
 *            (2 tan(φ_i/2), 0), φ_i the signed turning angle about +z (d2 = +z on every rest
 *            edge of a planar rod with +z joint normals); m̄ = 0 (the uniform rest twist between
 *            the two joint normals vanishes for +z normals); section scales 1.
 * Derivatives: forward mode through the same steps (JVP), and their transposes in reverse order
 * (VJP); cs_design_jvp / cs_design_vjp carry P's part. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/design.h"

/* Evaluation record of γ(s): interval, fraction, clamped. */
typedef struct ev_rec {
    int64_t k;
    double f;
    bool clamp;
} ev_rec;

/* A joint edge (stored at its canonical segment end). */
typedef struct jedge {
    bool used;
    int64_t node;      /* the joint's node */
    int64_t sa, sb;    /* arriving (kind 1) / leaving (kind 0) segment, -1 if absent */
    int64_t smin;      /* segment whose natural edge length is the active branch of the min */
    double den;        /* its divisor N - 1 + ½ free ends */
    ev_rec ea, eb;     /* evaluations on sa (lo) and sb (hi) */
    double lo[2], hi[2]; /* final, centred on the joint */
    double u[2], c;    /* unit (hi - lo) and |hi - lo| */
} jedge;

typedef struct rest_ctx {
    int64_t ns, nj, nn, N, m, nq, nseg_p; /* nseg_p: 5N - 3 rest parameters per segment */
    int64_t *na, *nb;  /* nodes of each segment */
    int64_t *ce;       /* 2 ns: canonical joint edge index of each segment end, -1 at a free end */
    int64_t *nfree;    /* ns: free ends of each segment */
    int64_t *joint_node; /* nj */
    double *R, *l, *t, *S; /* 2 m ns, (m-1) ns, 2 (m-1) ns, m ns */
    jedge *je;         /* 2 ns */
    double *V;         /* 2 (N+1) ns */
    ev_rec *ev;        /* (N+1) ns: inner vertex evaluations */
    int64_t *ia, *ib;  /* ns */
    double *P;         /* design samples 2 m ns (scratch for dP / P̄) */
} rest_ctx;

static void ctx_free(rest_ctx *c)
{
    cs_free(c->na), cs_free(c->nb), cs_free(c->ce), cs_free(c->nfree), cs_free(c->joint_node), cs_free(c->R), cs_free(c->l), cs_free(c->t);
    cs_free(c->S), cs_free(c->je), cs_free(c->V), cs_free(c->ev), cs_free(c->ia), cs_free(c->ib), cs_free(c->P);
    memset(c, 0, sizeof *c);
}

int64_t cs_design_rest_nparams(const cs_design *d, int64_t edges_per_segment)
{
    return cs_design_nsegments(d) * (5 * edges_per_segment - 3) + 3 * cs_design_njoints(d);
}

/* γ(s) on the rest curve of segment s (polyline_eval of linkage.c in the plane). */
static ev_rec eval_fwd(const rest_ctx *c, int64_t seg, double s, double out[2])
{
    const double *R = c->R + 2 * c->m * seg, *l = c->l + (c->m - 1) * seg;
    ev_rec e = {0, 0, false};
    for (int64_t k = 0; k + 1 < c->m; ++k) {
        if (s <= l[k] || k + 2 == c->m) {
            double r = s / l[k];
            e.k = k, e.f = fmin(fmax(r, 0.0), 1.0), e.clamp = !(r >= 0.0 && r <= 1.0);
            for (int i = 0; i < 2; ++i) out[i] = R[2 * k + i] + e.f * (R[2 * (k + 1) + i] - R[2 * k + i]);
            return e;
        }
        s -= l[k];
    }
    return e;
}

/* dγ for dR (2m of segment), dS (prefix) and dl, ds. */
static void eval_jvp(const rest_ctx *c, int64_t seg, const ev_rec *e, const double *dR, const double *dS,
                     const double *dl, double ds, double out[2])
{
    const double *R = c->R + 2 * c->m * seg, *l = c->l + (c->m - 1) * seg;
    int64_t k = e->k;
    double g = e->clamp ? 0.0 : (ds - dS[k] - e->f * dl[k]) / l[k];
    for (int i = 0; i < 2; ++i)
        out[i] = dR[2 * k + i] + e->f * (dR[2 * (k + 1) + i] - dR[2 * k + i]) + g * (R[2 * (k + 1) + i] - R[2 * k + i]);
}

/* Transpose: w → R̄, S̄, l̄ of the segment; returns s̄. */
static double eval_vjp(const rest_ctx *c, int64_t seg, const ev_rec *e, const double w[2], double *Rb, double *Sb,
                       double *lb)
{
    const double *R = c->R + 2 * c->m * seg, *l = c->l + (c->m - 1) * seg;
    int64_t k = e->k;
    for (int i = 0; i < 2; ++i) Rb[2 * k + i] += (1 - e->f) * w[i], Rb[2 * (k + 1) + i] += e->f * w[i];
    if (e->clamp) return 0;
    double g = (w[0] * (R[2 * (k + 1)] - R[2 * k]) + w[1] * (R[2 * (k + 1) + 1] - R[2 * k + 1])) / l[k];
    Sb[k] -= g, lb[k] -= e->f * g;
    return g;
}

/* Topology and forward pass at q; fills out (n entries) when not NULL. */
static cs_status rest_forward(cs_design *d, const double *q, int64_t n, double *out, rest_ctx *c, cs_error *err)
{
    memset(c, 0, sizeof *c);
    if (!d || !q) return cs_error_set(err, CS_ERR_INVALID, "design rest map: NULL argument");
    cs_rod_edge_props pr = {1.0, {1.0, 0.0, 1.0}, 1.0, 0.0}; /* any valid props: p does not depend on them */
    cs_design_linkage dl;
    cs_status st = cs_design_to_linkage_def(d, q, &pr, &dl, err);
    if (st != CS_OK) return st;
    int64_t ns = c->ns = dl.def.nsegments, N = c->N = dl.def.edges_per_segment, m = c->m = cs_design_segment_npoints(d);
    c->nj = dl.def.njoints, c->nn = cs_design_nnodes(d), c->nq = cs_design_nvars(d), c->nseg_p = 5 * N - 3;
    if (n != ns * c->nseg_p + 3 * c->nj) {
        cs_design_linkage_free(&dl);
        return cs_error_set(err, CS_ERR_INVALID, "design rest map: length %lld, expected %lld (edges_per_segment %lld)",
                            (long long)n, (long long)(ns * c->nseg_p + 3 * c->nj), (long long)N);
    }
    c->na = cs_malloc(sizeof(int64_t) * (size_t)ns), c->nb = cs_malloc(sizeof(int64_t) * (size_t)ns);
    c->ce = cs_malloc(sizeof(int64_t) * 2 * (size_t)ns), c->nfree = cs_malloc(sizeof(int64_t) * (size_t)ns);
    c->joint_node = cs_malloc(sizeof(int64_t) * (size_t)(c->nj > 0 ? c->nj : 1));
    c->R = cs_malloc(sizeof(double) * 2 * (size_t)(m * ns)), c->l = cs_malloc(sizeof(double) * (size_t)((m - 1) * ns));
    c->t = cs_malloc(sizeof(double) * 2 * (size_t)((m - 1) * ns)), c->S = cs_malloc(sizeof(double) * (size_t)(m * ns));
    c->je = cs_calloc(2 * (size_t)ns, sizeof(jedge)), c->V = cs_malloc(sizeof(double) * 2 * (size_t)((N + 1) * ns));
    c->ev = cs_calloc((size_t)((N + 1) * ns), sizeof(ev_rec));
    c->ia = cs_malloc(sizeof(int64_t) * (size_t)ns), c->ib = cs_malloc(sizeof(int64_t) * (size_t)ns);
    c->P = cs_malloc(sizeof(double) * 2 * (size_t)(m * ns));
    if (!c->na || !c->nb || !c->ce || !c->nfree || !c->joint_node || !c->R || !c->l || !c->t || !c->S || !c->je ||
        !c->V || !c->ev || !c->ia || !c->ib || !c->P) {
        cs_design_linkage_free(&dl), ctx_free(c);
        return cs_error_set(err, CS_ERR_NOMEM, "design rest map: out of memory");
    }
    for (int64_t v = 0; v < c->nn; ++v)
        if (cs_design_node_joint(d, v) >= 0) c->joint_node[cs_design_node_joint(d, v)] = v;
    /* rest curves, lengths, prefix arc lengths */
    for (int64_t s = 0; s < ns; ++s) {
        const cs_linkage_segment_def *sd = &dl.def.segments[s];
        cs_design_segment(d, s, NULL, &c->na[s], &c->nb[s]);
        c->nfree[s] = (sd->joint_start < 0) + (sd->joint_end < 0);
        double *R = c->R + 2 * m * s, *l = c->l + (m - 1) * s, *t = c->t + 2 * (m - 1) * s, *S = c->S + m * s;
        for (int64_t k = 0; k < m; ++k) R[2 * k] = sd->points[3 * k], R[2 * k + 1] = sd->points[3 * k + 1];
        R[0] = q[2 * c->na[s]], R[1] = q[2 * c->na[s] + 1];
        R[2 * (m - 1)] = q[2 * c->nb[s]], R[2 * (m - 1) + 1] = q[2 * c->nb[s] + 1];
        S[0] = 0;
        for (int64_t k = 0; k + 1 < m; ++k) {
            double dx = R[2 * (k + 1)] - R[2 * k], dy = R[2 * (k + 1) + 1] - R[2 * k + 1];
            l[k] = sqrt(dx * dx + dy * dy);
            if (!(l[k] > 0)) {
                cs_design_linkage_free(&dl), ctx_free(c);
                return cs_error_set(err, CS_ERR_INVALID, "design rest map: segment %lld has a zero-length piece",
                                    (long long)s);
            }
            t[2 * k] = dx / l[k], t[2 * k + 1] = dy / l[k];
            S[k + 1] = S[k] + l[k];
        }
        /* canonical joint edge of each end: the arriving segment's end, when the rod goes on */
        for (int e = 0; e < 2; ++e) {
            int64_t j = e == 0 ? sd->joint_start : sd->joint_end;
            if (j < 0) {
                c->ce[2 * s + e] = -1;
                continue;
            }
            bool shared = e == 0 && s > 0 && dl.def.segments[s - 1].rod == sd->rod && dl.def.segments[s - 1].joint_end == j;
            int64_t idx = shared ? 2 * (s - 1) + 1 : 2 * s + e;
            if (e == 0 && !shared) { /* the first segment of a closed rod shares with its last one */
                int64_t t = s;
                while (t + 1 < ns && dl.def.segments[t + 1].rod == sd->rod) ++t;
                if (t > s && dl.def.segments[t].joint_end == j) idx = 2 * t + 1;
            }
            c->ce[2 * s + e] = idx;
            jedge *x = &c->je[idx];
            if (!x->used) x->used = true, x->sa = x->sb = -1, x->node = c->joint_node[j];
            if (e == 0) x->sb = s;
            else x->sa = s;
        }
    }
    /* joint edges */
    for (int64_t i = 0; i < 2 * ns; ++i) {
        jedge *x = &c->je[i];
        if (!x->used) continue;
        double len = INFINITY;
        x->smin = -1;
        for (int e = 0; e < 2; ++e) {
            int64_t s = e == 0 ? x->sa : x->sb; /* segment order: the arriving one comes first */
            if (s < 0) continue;
            double den = (double)N - 1.0 + 0.5 * (double)c->nfree[s], v = c->S[m * s + m - 1] / den;
            if (x->smin < 0 || v < len) x->smin = s, x->den = den;
            len = fmin(len, v);
        }
        double lo[2], hi[2];
        const double *p = q + 2 * x->node;
        if (x->sb >= 0) x->eb = eval_fwd(c, x->sb, 0.5 * len, hi);
        if (x->sa >= 0) x->ea = eval_fwd(c, x->sa, c->S[m * x->sa + m - 1] - 0.5 * len, lo);
        for (int k = 0; k < 2; ++k) {
            if (x->sa < 0) lo[k] = 2 * p[k] - hi[k];
            if (x->sb < 0) hi[k] = 2 * p[k] - lo[k];
            double shift = p[k] - 0.5 * (lo[k] + hi[k]);
            x->lo[k] = lo[k] + shift, x->hi[k] = hi[k] + shift;
        }
        double dx = x->hi[0] - x->lo[0], dy = x->hi[1] - x->lo[1];
        x->c = sqrt(dx * dx + dy * dy);
        if (!(x->c > 0)) {
            cs_design_linkage_free(&dl), ctx_free(c);
            return cs_error_set(err, CS_ERR_INVALID, "design rest map: zero-length joint edge at node %lld",
                                (long long)x->node);
        }
        x->u[0] = dx / x->c, x->u[1] = dy / x->c;
    }
    /* segment vertices and rest parameters */
    for (int64_t s = 0; s < ns; ++s) {
        double *v = c->V + 2 * (N + 1) * s, L = c->S[m * s + m - 1], sa = 0, sb = L;
        const double *R = c->R + 2 * m * s;
        int64_t ia = 0, ib = N;
        for (int e = 0; e < 2; ++e) {
            int64_t idx = c->ce[2 * s + e];
            if (idx < 0) {
                v[e ? 2 * N : 0] = R[e ? 2 * (m - 1) : 0], v[(e ? 2 * N : 0) + 1] = R[(e ? 2 * (m - 1) : 0) + 1];
                continue;
            }
            const jedge *x = &c->je[idx];
            int64_t k = e == 0 ? 0 : N - 1;
            v[2 * k] = x->lo[0], v[2 * k + 1] = x->lo[1], v[2 * k + 2] = x->hi[0], v[2 * k + 3] = x->hi[1];
            if (e == 0) ia = 1, sa = 0.5 * x->c;
            else ib = N - 1, sb = L - 0.5 * x->c;
        }
        c->ia[s] = ia, c->ib[s] = ib;
        for (int64_t k = ia + 1; k < ib; ++k)
            c->ev[(N + 1) * s + k] = eval_fwd(c, s, sa + (double)(k - ia) * (sb - sa) / (double)(ib - ia), v + 2 * k);
        for (int64_t k = 0; k + 1 < N; ++k) {
            double e0[2] = {v[2 * k + 2] - v[2 * k], v[2 * k + 3] - v[2 * k + 1]};
            double e1[2] = {v[2 * k + 4] - v[2 * k + 2], v[2 * k + 5] - v[2 * k + 3]};
            double l0 = sqrt(e0[0] * e0[0] + e0[1] * e0[1]), l1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1]);
            double chi = 1.0 + (e0[0] * e1[0] + e0[1] * e1[1]) / (l0 * l1);
            if (!(l0 > 0) || !(l1 > 0) || !(chi > 1e-12)) {
                cs_design_linkage_free(&dl), ctx_free(c);
                return cs_error_set(err, CS_ERR_INVALID,
                                    "design rest map: segment %lld: degenerate rest polyline at vertex %lld",
                                    (long long)s, (long long)(k + 1));
            }
        }
        if (!out) continue;
        double *p = out + c->nseg_p * s;
        for (int64_t j = 0; j < N; ++j) {
            double dx = v[2 * j + 2] - v[2 * j], dy = v[2 * j + 3] - v[2 * j + 1];
            p[j] = sqrt(dx * dx + dy * dy);
        }
        for (int64_t i = 1; i < N; ++i) {
            double t0[2] = {(v[2 * i] - v[2 * i - 2]) / p[i - 1], (v[2 * i + 1] - v[2 * i - 1]) / p[i - 1]};
            double t1[2] = {(v[2 * i + 2] - v[2 * i]) / p[i], (v[2 * i + 3] - v[2 * i + 1]) / p[i]};
            double chi = 1.0 + t0[0] * t1[0] + t0[1] * t1[1];
            p[N + 2 * (i - 1)] = (t0[0] * t1[1] - t0[1] * t1[0]) * (2.0 / chi);
            p[N + 2 * (i - 1) + 1] = 0;
            p[3 * N - 2 + i - 1] = 0;
        }
        for (int64_t j = 0; j < N; ++j) p[4 * N - 3 + j] = 1;
    }
    if (out) {
        double *jp = out + c->nseg_p * ns;
        for (int64_t j = 0; j < c->nj; ++j)
            jp[3 * j] = q[2 * c->joint_node[j]], jp[3 * j + 1] = q[2 * c->joint_node[j] + 1], jp[3 * j + 2] = 0;
    }
    cs_design_linkage_free(&dl);
    return CS_OK;
}

cs_status cs_design_rest_params(cs_design *d, const double *q, int64_t n, double *out, cs_error *err)
{
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "design rest map: NULL output");
    rest_ctx c;
    cs_status st = rest_forward(d, q, n, out, &c, err);
    if (st == CS_OK) ctx_free(&c);
    return st;
}

/* ∂κ/∂(e0, e1) of κ = 2 (t0 × t1)·ẑ / (1 + t0·t1), t = e/|e|: gradient into g0, g1. */
static void kappa_grad(const double e0[2], const double e1[2], double g0[2], double g1[2])
{
    double l0 = sqrt(e0[0] * e0[0] + e0[1] * e0[1]), l1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1]);
    double t0[2] = {e0[0] / l0, e0[1] / l0}, t1[2] = {e1[0] / l1, e1[1] / l1};
    double cr = t0[0] * t1[1] - t0[1] * t1[0], chi = 1.0 + t0[0] * t1[0] + t0[1] * t1[1];
    double cb = 2.0 / chi, db = -2.0 * cr / (chi * chi);
    double tb0[2] = {cb * t1[1] + db * t1[0], -cb * t1[0] + db * t1[1]};
    double tb1[2] = {-cb * t0[1] + db * t0[0], cb * t0[0] + db * t0[1]};
    double p0 = tb0[0] * t0[0] + tb0[1] * t0[1], p1 = tb1[0] * t1[0] + tb1[1] * t1[1];
    for (int i = 0; i < 2; ++i) g0[i] = (tb0[i] - p0 * t0[i]) / l0, g1[i] = (tb1[i] - p1 * t1[i]) / l1;
}

cs_status cs_design_rest_jvp(cs_design *d, const double *q, const double *dq, int64_t n, double *dout, cs_error *err)
{
    if (!dq || !dout) return cs_error_set(err, CS_ERR_INVALID, "design rest map: NULL argument");
    rest_ctx c;
    cs_status st = rest_forward(d, q, n, NULL, &c, err);
    if (st != CS_OK) return st;
    int64_t ns = c.ns, m = c.m, N = c.N;
    double *dR = cs_malloc(sizeof(double) * 2 * (size_t)(m * ns)), *dl = cs_malloc(sizeof(double) * (size_t)((m - 1) * ns));
    double *dS = cs_malloc(sizeof(double) * (size_t)(m * ns)), *dje = cs_calloc(4 * 2 * (size_t)ns, sizeof(double));
    double *dV = cs_malloc(sizeof(double) * 2 * (size_t)(N + 1));
    if (!dR || !dl || !dS || !dje || !dV) {
        st = cs_error_set(err, CS_ERR_NOMEM, "design rest map: out of memory");
        goto done;
    }
    if ((st = cs_design_jvp(d, q, dq, c.P, err)) != CS_OK) goto done;
    for (int64_t s = 0; s < ns; ++s) {
        double *r = dR + 2 * m * s, *L = dl + (m - 1) * s, *S = dS + m * s;
        const double *t = c.t + 2 * (m - 1) * s;
        memcpy(r, c.P + 2 * m * s, sizeof(double) * 2 * (size_t)m);
        r[0] = dq[2 * c.na[s]], r[1] = dq[2 * c.na[s] + 1];
        r[2 * (m - 1)] = dq[2 * c.nb[s]], r[2 * (m - 1) + 1] = dq[2 * c.nb[s] + 1];
        S[0] = 0;
        for (int64_t k = 0; k + 1 < m; ++k) {
            L[k] = t[2 * k] * (r[2 * k + 2] - r[2 * k]) + t[2 * k + 1] * (r[2 * k + 3] - r[2 * k + 1]);
            S[k + 1] = S[k] + L[k];
        }
    }
    /* joint edges: dje[4 i ..] = (dlo', dhi') */
    for (int64_t i = 0; i < 2 * ns; ++i) {
        const jedge *x = &c.je[i];
        if (!x->used) continue;
        double dlen = dS[m * x->smin + m - 1] / x->den, dlo[2] = {0, 0}, dhi[2] = {0, 0};
        const double *dp = dq + 2 * x->node;
        if (x->sb >= 0)
            eval_jvp(&c, x->sb, &x->eb, dR + 2 * m * x->sb, dS + m * x->sb, dl + (m - 1) * x->sb, 0.5 * dlen, dhi);
        if (x->sa >= 0)
            eval_jvp(&c, x->sa, &x->ea, dR + 2 * m * x->sa, dS + m * x->sa, dl + (m - 1) * x->sa,
                     dS[m * x->sa + m - 1] - 0.5 * dlen, dlo);
        for (int k = 0; k < 2; ++k) {
            if (x->sa < 0) dlo[k] = 2 * dp[k] - dhi[k];
            if (x->sb < 0) dhi[k] = 2 * dp[k] - dlo[k];
            dje[4 * i + k] = dp[k] + 0.5 * (dlo[k] - dhi[k]);
            dje[4 * i + 2 + k] = dp[k] + 0.5 * (dhi[k] - dlo[k]);
        }
    }
    for (int64_t s = 0; s < ns; ++s) {
        const double *r = dR + 2 * m * s, *v = c.V + 2 * (N + 1) * s;
        double dL = dS[m * s + m - 1], dsa = 0, dsb = dL;
        for (int e = 0; e < 2; ++e) {
            int64_t idx = c.ce[2 * s + e];
            if (idx < 0) {
                dV[e ? 2 * N : 0] = r[e ? 2 * (m - 1) : 0], dV[(e ? 2 * N : 0) + 1] = r[(e ? 2 * (m - 1) : 0) + 1];
                continue;
            }
            const jedge *x = &c.je[idx];
            const double *dj = dje + 4 * idx;
            int64_t k = e == 0 ? 0 : N - 1;
            memcpy(dV + 2 * k, dj, sizeof(double) * 4);
            double dc = x->u[0] * (dj[2] - dj[0]) + x->u[1] * (dj[3] - dj[1]);
            if (e == 0) dsa = 0.5 * dc;
            else dsb = dL - 0.5 * dc;
        }
        int64_t ia = c.ia[s], ib = c.ib[s];
        for (int64_t k = ia + 1; k < ib; ++k) {
            double a = (double)(k - ia) / (double)(ib - ia);
            eval_jvp(&c, s, &c.ev[(N + 1) * s + k], r, dS + m * s, dl + (m - 1) * s, dsa + a * (dsb - dsa), dV + 2 * k);
        }
        double *p = dout + c.nseg_p * s;
        for (int64_t j = 0; j < N; ++j) {
            double ex = v[2 * j + 2] - v[2 * j], ey = v[2 * j + 3] - v[2 * j + 1], le = sqrt(ex * ex + ey * ey);
            p[j] = (ex * (dV[2 * j + 2] - dV[2 * j]) + ey * (dV[2 * j + 3] - dV[2 * j + 1])) / le;
        }
        for (int64_t i = 1; i < N; ++i) {
            double e0[2] = {v[2 * i] - v[2 * i - 2], v[2 * i + 1] - v[2 * i - 1]};
            double e1[2] = {v[2 * i + 2] - v[2 * i], v[2 * i + 3] - v[2 * i + 1]};
            double g0[2], g1[2];
            kappa_grad(e0, e1, g0, g1);
            double de0[2] = {dV[2 * i] - dV[2 * i - 2], dV[2 * i + 1] - dV[2 * i - 1]};
            double de1[2] = {dV[2 * i + 2] - dV[2 * i], dV[2 * i + 3] - dV[2 * i + 1]};
            p[N + 2 * (i - 1)] = g0[0] * de0[0] + g0[1] * de0[1] + g1[0] * de1[0] + g1[1] * de1[1];
            p[N + 2 * (i - 1) + 1] = 0;
            p[3 * N - 2 + i - 1] = 0;
        }
        for (int64_t j = 0; j < N; ++j) p[4 * N - 3 + j] = 0;
    }
    {
        double *jp = dout + c.nseg_p * ns;
        for (int64_t j = 0; j < c.nj; ++j)
            jp[3 * j] = dq[2 * c.joint_node[j]], jp[3 * j + 1] = dq[2 * c.joint_node[j] + 1], jp[3 * j + 2] = 0;
    }
done:
    cs_free(dR), cs_free(dl), cs_free(dS), cs_free(dje), cs_free(dV);
    ctx_free(&c);
    return st;
}

cs_status cs_design_rest_vjp(cs_design *d, const double *q, const double *w, int64_t n, double *gq, cs_error *err)
{
    if (!w || !gq) return cs_error_set(err, CS_ERR_INVALID, "design rest map: NULL argument");
    rest_ctx c;
    cs_status st = rest_forward(d, q, n, NULL, &c, err);
    if (st != CS_OK) return st;
    int64_t ns = c.ns, m = c.m, N = c.N;
    double *Rb = cs_calloc(2 * (size_t)(m * ns), sizeof(double)), *lb = cs_calloc((size_t)((m - 1) * ns), sizeof(double));
    double *Sb = cs_calloc((size_t)(m * ns), sizeof(double)), *jb = cs_calloc(4 * 2 * (size_t)ns, sizeof(double));
    double *Vb = cs_malloc(sizeof(double) * 2 * (size_t)(N + 1)), *gn = cs_calloc(2 * (size_t)c.nn, sizeof(double));
    if (!Rb || !lb || !Sb || !jb || !Vb || !gn) {
        st = cs_error_set(err, CS_ERR_NOMEM, "design rest map: out of memory");
        goto done;
    }
    for (int64_t j = 0; j < c.nj; ++j)
        gn[2 * c.joint_node[j]] += w[c.nseg_p * ns + 3 * j], gn[2 * c.joint_node[j] + 1] += w[c.nseg_p * ns + 3 * j + 1];
    for (int64_t s = 0; s < ns; ++s) {
        const double *v = c.V + 2 * (N + 1) * s, *p = w + c.nseg_p * s;
        double *rb = Rb + 2 * m * s, *sb_ = Sb + m * s, *lb_ = lb + (m - 1) * s;
        memset(Vb, 0, sizeof(double) * 2 * (size_t)(N + 1));
        for (int64_t j = 0; j < N; ++j) {
            double ex = v[2 * j + 2] - v[2 * j], ey = v[2 * j + 3] - v[2 * j + 1], le = sqrt(ex * ex + ey * ey);
            double bx = p[j] * ex / le, by = p[j] * ey / le;
            Vb[2 * j + 2] += bx, Vb[2 * j + 3] += by, Vb[2 * j] -= bx, Vb[2 * j + 1] -= by;
        }
        for (int64_t i = 1; i < N; ++i) {
            double e0[2] = {v[2 * i] - v[2 * i - 2], v[2 * i + 1] - v[2 * i - 1]};
            double e1[2] = {v[2 * i + 2] - v[2 * i], v[2 * i + 3] - v[2 * i + 1]};
            double g0[2], g1[2], wk = p[N + 2 * (i - 1)];
            kappa_grad(e0, e1, g0, g1);
            for (int k = 0; k < 2; ++k) {
                Vb[2 * (i - 1) + k] -= wk * g0[k];
                Vb[2 * i + k] += wk * (g0[k] - g1[k]);
                Vb[2 * (i + 1) + k] += wk * g1[k];
            }
        }
        int64_t ia = c.ia[s], ib = c.ib[s];
        double sab = 0, sbb = 0;
        for (int64_t k = ia + 1; k < ib; ++k) {
            double a = (double)(k - ia) / (double)(ib - ia);
            double g = eval_vjp(&c, s, &c.ev[(N + 1) * s + k], Vb + 2 * k, rb, sb_, lb_);
            sab += (1 - a) * g, sbb += a * g;
        }
        sb_[m - 1] += sbb; /* s_b = L - ½ c (joint end) or L (free end) */
        for (int e = 0; e < 2; ++e) {
            int64_t idx = c.ce[2 * s + e];
            if (idx < 0) {
                int64_t r = e ? 2 * (m - 1) : 0, k = e ? 2 * N : 0;
                rb[r] += Vb[k], rb[r + 1] += Vb[k + 1];
                continue;
            }
            const jedge *x = &c.je[idx];
            double *b = jb + 4 * idx;
            int64_t k = e == 0 ? 0 : N - 1;
            for (int i = 0; i < 4; ++i) b[i] += Vb[2 * k + i];
            double cb = e == 0 ? 0.5 * sab : -0.5 * sbb;
            b[0] -= cb * x->u[0], b[1] -= cb * x->u[1], b[2] += cb * x->u[0], b[3] += cb * x->u[1];
        }
    }
    for (int64_t i = 0; i < 2 * ns; ++i) {
        const jedge *x = &c.je[i];
        if (!x->used) continue;
        const double *b = jb + 4 * i;
        double *gp = gn + 2 * x->node, lob[2], hib[2];
        for (int k = 0; k < 2; ++k) {
            gp[k] += b[k] + b[2 + k];
            lob[k] = 0.5 * (b[k] - b[2 + k]), hib[k] = 0.5 * (b[2 + k] - b[k]);
            if (x->sa < 0) gp[k] += 2 * lob[k], hib[k] -= lob[k], lob[k] = 0;
            if (x->sb < 0) gp[k] += 2 * hib[k], lob[k] -= hib[k], hib[k] = 0;
        }
        double lenb = 0;
        if (x->sb >= 0) {
            int64_t s = x->sb;
            lenb += 0.5 * eval_vjp(&c, s, &x->eb, hib, Rb + 2 * m * s, Sb + m * s, lb + (m - 1) * s);
        }
        if (x->sa >= 0) {
            int64_t s = x->sa;
            double g = eval_vjp(&c, s, &x->ea, lob, Rb + 2 * m * s, Sb + m * s, lb + (m - 1) * s);
            Sb[m * s + m - 1] += g, lenb -= 0.5 * g;
        }
        Sb[m * x->smin + m - 1] += lenb / x->den;
    }
    for (int64_t s = 0; s < ns; ++s) {
        double *rb = Rb + 2 * m * s, *sb_ = Sb + m * s, *lb_ = lb + (m - 1) * s, acc = 0;
        const double *t = c.t + 2 * (m - 1) * s;
        for (int64_t i = m - 2; i >= 0; --i) {
            acc += sb_[i + 1]; /* S_k = Σ_{i<k} l_i */
            lb_[i] += acc;
            rb[2 * i + 2] += lb_[i] * t[2 * i], rb[2 * i + 3] += lb_[i] * t[2 * i + 1];
            rb[2 * i] -= lb_[i] * t[2 * i], rb[2 * i + 1] -= lb_[i] * t[2 * i + 1];
        }
        gn[2 * c.na[s]] += rb[0], gn[2 * c.na[s] + 1] += rb[1];
        gn[2 * c.nb[s]] += rb[2 * (m - 1)], gn[2 * c.nb[s] + 1] += rb[2 * (m - 1) + 1];
        rb[0] = rb[1] = rb[2 * (m - 1)] = rb[2 * (m - 1) + 1] = 0;
    }
    if ((st = cs_design_vjp(d, q, Rb, gq, err)) != CS_OK) goto done;
    for (int64_t i = 0; i < 2 * c.nn; ++i) gq[i] += gn[i];
done:
    cs_free(Rb), cs_free(lb), cs_free(Sb), cs_free(jb), cs_free(Vb), cs_free(gn);
    ctx_free(&c);
    return st;
}
