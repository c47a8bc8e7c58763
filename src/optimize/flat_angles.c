/* Flat opening angles of a design and the minimum opening angle constraint of C-shell design
 * optimization (thesis §3.5; include/cshell/design_terms.h, docs/equations.md "Design
 * optimization").
 *
 * The flat linkage's opening angle at joint j (src/linkage/linkage.c, build_joints) is the angle
 * about +z from d_A to d_B, d the sum of the rest joint-edge tangents of the rod's segment ends
 * at the joint, plus π when it is not positive. Here the tangents come from the rest vector
 * p(q) (cs_design_rest_params, the rods' own rest quantities): a segment's rod has edges
 * ê_j = l̄_j (cos Φ_j, sin Φ_j) in a frame of its own, Φ_0 = 0, Φ_j = Σ_{i<=j} φ_i, with the
 * turning angles φ_i = 2 atan(κ̄_i/2) (κ̄_i = 2 tan(φ_i/2) for planar rods, design.h); its
 * nodes sit at vertex 0 (free end) or at the midpoint of the joint edge (joint), so the chord
 * between them is D = Σ_j c_j ê_j, c_j = 1 except ½ for a joint edge. The rod is placed by
 * turning D onto the chord C = c_b − c_a of the design: θ_0 = ∠C − ∠D, and the joint-edge
 * tangents are at θ_0 (start) and θ_0 + Φ_{N−1} (end). The angle of a sum of two unit vectors
 * is the mean of their angles, so a rod through a joint has ψ = θ_1 + ½ wrap(θ_2 − θ_1) and
 *   α = wrap(ψ_B − ψ_A) (+ π when <= 0), wrap into (−π, π].
 * Derivatives: ∂∠C/∂C = J C/|C|² (J the rotation by +90°), likewise for D; ∂ê_j/∂Φ_j = J ê_j;
 * dφ/dκ̄ = 1/(1 + κ̄²/4); then cs_design_rest_vjp, plus the direct part through C. */
#include <math.h>
#include <string.h>

#include "cshell/design_terms.h"
#include "geom/graph.h"

typedef struct angle_ctx {
    int64_t ns, N, nn, nj, nq, n;
    int64_t *sa, *sb;   /* nodes of every segment */
    int64_t *ends;      /* 4 per joint: 2 per slot (A, B), segment end 2 s + e (e = 1: end), -1 none */
    double *p, *th, *pb; /* rest vector, 2 tangent angles per segment, rest adjoint (n) */
} angle_ctx;

static void ctx_free(angle_ctx *c)
{
    cs_free(c->sa), cs_free(c->sb), cs_free(c->ends), cs_free(c->p), cs_free(c->th), cs_free(c->pb);
    memset(c, 0, sizeof *c);
}

static double wrap(double x) { return remainder(x, 2 * CS_PI); }

/* Curve families (the linkage's rod colouring) and the segment ends at every joint. */
static cs_status topology(const cs_design *d, angle_ctx *c, cs_error *err)
{
    int64_t nc = cs_design_ncurves(d), ns = c->ns;
    int64_t *len = cs_calloc((size_t)nc, sizeof(int64_t)), *nodes = cs_malloc(sizeof(int64_t) * (size_t)(ns + nc));
    int64_t *owner = cs_malloc(sizeof(int64_t) * 2 * (size_t)c->nn);
    const int64_t **seq = cs_malloc(sizeof(int64_t *) * (size_t)nc);
    int *family = cs_malloc(sizeof(int) * (size_t)nc);
    cs_status st = len && nodes && owner && seq && family ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "flat angles: out of memory");
    if (st == CS_OK) {
        for (int64_t v = 0; v < 2 * c->nn; ++v) owner[v] = -1;
        int64_t *o = nodes;
        for (int64_t s = 0, cur = -1; s < ns; ++s) {
            int64_t cv;
            cs_design_segment(d, s, &cv, NULL, NULL);
            if (cv != cur) seq[cv] = o, *o++ = c->sa[s], len[cv] = 1, cur = cv;
            *o++ = c->sb[s], ++len[cv];
        }
        for (int64_t cv = 0; cv < nc; ++cv)
            for (int64_t i = 0; i < len[cv]; ++i) {
                int64_t v = seq[cv][i];
                owner[2 * v + (owner[2 * v] >= 0)] = cv;
            }
        csi_graph_conflict cf;
        st = csi_graph_two_colour_sequences(nc, len, seq, owner, family, &cf);
        if (st == CS_ERR_NOMEM) cs_error_set(err, st, "flat angles: out of memory");
        else if (st != CS_OK)
            cs_error_set(err, st, "flat angles: the curve graph is not bipartite: curves %lld and %lld meet at node %lld "
                                  "and are in the same family",
                         (long long)cf.u, (long long)cf.v, (long long)cf.label);
    }
    if (st == CS_OK) {
        for (int64_t i = 0; i < 4 * c->nj; ++i) c->ends[i] = -1;
        for (int64_t s = 0; s < ns; ++s) {
            int64_t cv;
            cs_design_segment(d, s, &cv, NULL, NULL);
            for (int e = 0; e < 2; ++e) {
                int64_t j = cs_design_node_joint(d, e ? c->sb[s] : c->sa[s]);
                if (j < 0) continue;
                int64_t *slot = c->ends + 4 * j + 2 * family[cv];
                slot[slot[0] >= 0] = 2 * s + e; /* a curve passes a node once: at most two ends */
            }
        }
    }
    cs_free(len), cs_free(nodes), cs_free(owner), cs_free(seq), cs_free(family);
    return st;
}

/* Tangent angles of segment s (forward), or with the adjoints w0 (start) and w1 (end) of those
 * angles, pb += their rest-vector adjoint and gq += the chord part (reverse). */
static void segment_angles(angle_ctx *c, const cs_design *d, const double *q, int64_t s, const double *w,
                           double *pb, double *gq)
{
    int64_t N = c->N, a = c->sa[s], b = c->sb[s];
    const double *p = c->p + (5 * N - 3) * s;
    bool ja = cs_design_node_joint(d, a) >= 0, jb = cs_design_node_joint(d, b) >= 0;
    double C[2] = {q[2 * b] - q[2 * a], q[2 * b + 1] - q[2 * a + 1]}, D[2] = {0, 0}, Phi = 0;
    for (int64_t j = 0; j < N; ++j) {
        if (j > 0) Phi += 2 * atan(0.5 * p[N + 2 * (j - 1)]);
        double cj = 1 - (j == 0 && ja ? 0.5 : 0) - (j == N - 1 && jb ? 0.5 : 0);
        D[0] += cj * p[j] * cos(Phi), D[1] += cj * p[j] * sin(Phi);
    }
    if (!w) {
        double th0 = atan2(C[1], C[0]) - atan2(D[1], D[0]);
        c->th[2 * s] = th0, c->th[2 * s + 1] = th0 + Phi;
        return;
    }
    double W = w[0] + w[1], cc = C[0] * C[0] + C[1] * C[1], dd = D[0] * D[0] + D[1] * D[1];
    double gC[2] = {-W * C[1] / cc, W * C[0] / cc}, gD[2] = {W * D[1] / dd, -W * D[0] / dd};
    gq[2 * b] += gC[0], gq[2 * b + 1] += gC[1], gq[2 * a] -= gC[0], gq[2 * a + 1] -= gC[1];
    /* Φ̄_j into pb's κ̄ slots first (suffix sums below), l̄_j directly */
    double *g = pb + (5 * N - 3) * s;
    Phi = 0;
    double *phib = c->th + 2 * c->ns; /* N scratch entries after the angles */
    for (int64_t j = 0; j < N; ++j) {
        if (j > 0) Phi += 2 * atan(0.5 * p[N + 2 * (j - 1)]);
        double cj = 1 - (j == 0 && ja ? 0.5 : 0) - (j == N - 1 && jb ? 0.5 : 0), cs = cos(Phi), sn = sin(Phi);
        g[j] += cj * (gD[0] * cs + gD[1] * sn);
        phib[j] = cj * p[j] * (-gD[0] * sn + gD[1] * cs) + (j == N - 1 ? w[1] : 0);
    }
    double acc = 0;
    for (int64_t i = N - 1; i >= 1; --i) {
        acc += phib[i];
        double k = p[N + 2 * (i - 1)];
        g[N + 2 * (i - 1)] += acc / (1 + 0.25 * k * k);
    }
}

/* Forward pass: topology, p(q), every segment's tangent angles. */
static cs_status angles_forward(cs_design *d, const double *q, angle_ctx *c, cs_error *err)
{
    memset(c, 0, sizeof *c);
    if (!d || !q) return cs_error_set(err, CS_ERR_INVALID, "flat angles: NULL argument");
    c->ns = cs_design_nsegments(d), c->N = cs_design_edges_per_segment(d), c->nn = cs_design_nnodes(d);
    c->nj = cs_design_njoints(d), c->nq = cs_design_nvars(d), c->n = cs_design_rest_nparams(d, c->N);
    c->sa = cs_malloc(sizeof(int64_t) * (size_t)c->ns), c->sb = cs_malloc(sizeof(int64_t) * (size_t)c->ns);
    c->ends = cs_malloc(sizeof(int64_t) * 4 * (size_t)(c->nj > 0 ? c->nj : 1));
    c->p = cs_malloc(sizeof(double) * (size_t)c->n), c->th = cs_malloc(sizeof(double) * (size_t)(2 * c->ns + c->N));
    if (!c->sa || !c->sb || !c->ends || !c->p || !c->th) {
        ctx_free(c);
        return cs_error_set(err, CS_ERR_NOMEM, "flat angles: out of memory");
    }
    for (int64_t s = 0; s < c->ns; ++s) cs_design_segment(d, s, NULL, &c->sa[s], &c->sb[s]);
    cs_status st = topology(d, c, err);
    if (st == CS_OK) st = cs_design_rest_params(d, q, c->n, c->p, err);
    for (int64_t s = 0; s < c->ns && st == CS_OK; ++s) segment_angles(c, d, q, s, NULL, NULL, NULL);
    if (st != CS_OK) ctx_free(c);
    return st;
}

/* Mean tangent angle of slot (A or B) at joint j. */
static double slot_angle(const angle_ctx *c, int64_t j, int slot)
{
    const int64_t *e = c->ends + 4 * j + 2 * slot;
    double t1 = c->th[e[0]];
    return e[1] < 0 ? t1 : t1 + 0.5 * wrap(c->th[e[1]] - t1);
}

/* α from the forward pass. */
static cs_status angles_eval(const angle_ctx *c, double *alpha, cs_error *err)
{
    for (int64_t j = 0; j < c->nj; ++j) {
        double a = wrap(slot_angle(c, j, 1) - slot_angle(c, j, 0));
        if (a <= 0) a += CS_PI;
        if (!(fabs(sin(a)) > 1e-9)) {
            int64_t e = c->ends[4 * j], node = e % 2 ? c->sb[e / 2] : c->sa[e / 2];
            return cs_error_set(err, CS_ERR_INVALID, "flat angles: the curves at joint %lld (node %lld) are parallel",
                                (long long)j, (long long)node);
        }
        alpha[j] = a;
    }
    return CS_OK;
}

/* gq = (∂α/∂q)ᵀ w after the forward pass. */
static cs_status angles_vjp(angle_ctx *c, cs_design *d, const double *q, const double *w, double *gq, cs_error *err)
{
    double *wt = cs_calloc(2 * (size_t)c->ns, sizeof(double)), *gn = cs_calloc((size_t)c->nq, sizeof(double));
    c->pb = cs_calloc((size_t)c->n, sizeof(double));
    cs_status st = wt && gn && c->pb ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "flat angles: out of memory");
    /* α = ψ_B − ψ_A (+ const); ψ = θ (one end) or the mean of the two ends' θ */
    for (int64_t j = 0; j < c->nj && st == CS_OK; ++j)
        for (int slot = 0; slot < 2; ++slot) {
            const int64_t *e = c->ends + 4 * j + 2 * slot;
            double sg = slot ? w[j] : -w[j];
            if (e[1] < 0) wt[e[0]] += sg;
            else wt[e[0]] += 0.5 * sg, wt[e[1]] += 0.5 * sg;
        }
    for (int64_t s = 0; s < c->ns && st == CS_OK; ++s) segment_angles(c, d, q, s, wt + 2 * s, c->pb, gn);
    if (st == CS_OK) st = cs_design_rest_vjp(d, q, c->pb, c->n, gq, err);
    if (st == CS_OK)
        for (int64_t i = 0; i < c->nq; ++i) gq[i] += gn[i];
    cs_free(wt), cs_free(gn);
    return st;
}

cs_status cs_flat_angles(cs_design *d, const double *q, double *alpha, cs_error *err)
{
    if (!alpha) return cs_error_set(err, CS_ERR_INVALID, "flat angles: NULL output");
    angle_ctx c;
    cs_status st = angles_forward(d, q, &c, err);
    if (st == CS_OK) st = angles_eval(&c, alpha, err), ctx_free(&c);
    return st;
}

cs_status cs_flat_angles_vjp(cs_design *d, const double *q, const double *w, double *gq, cs_error *err)
{
    if (!w || !gq) return cs_error_set(err, CS_ERR_INVALID, "flat angles: NULL argument");
    if (d && !cs_all_finite(w, (size_t)cs_design_njoints(d)))
        return cs_error_set(err, CS_ERR_INVALID, "flat angles: adjoint vector not finite");
    angle_ctx c;
    cs_status st = angles_forward(d, q, &c, err);
    if (st == CS_OK) st = angles_vjp(&c, d, q, w, gq, err), ctx_free(&c);
    return st;
}

double cs_soft_min(int64_t n, const double *x, double s, double *grad)
{
    CS_ASSERT(n >= 1 && s > 0 && x);
    double m = x[0], sum = 0;
    for (int64_t i = 1; i < n; ++i) m = fmin(m, x[i]);
    for (int64_t i = 0; i < n; ++i) sum += exp(-(x[i] - m) / s);
    if (grad)
        for (int64_t i = 0; i < n; ++i) grad[i] = exp(-(x[i] - m) / s) / sum;
    return m - s * log(sum);
}

cs_min_angle_def cs_min_angle_def_default(void)
{
    cs_min_angle_def d = {0.01, CS_PI / 128, false};
    return d;
}

cs_status cs_min_angle_constraint(cs_design *d, const double *q, const cs_min_angle_def *def, double *value,
                                  double *grad, double *alpha, cs_error *err)
{
    if (!d || !def || !value) return cs_error_set(err, CS_ERR_INVALID, "min angle constraint: NULL argument");
    if (!(def->s > 0) || !isfinite(def->s) || !isfinite(def->epsilon))
        return cs_error_set(err, CS_ERR_INVALID, "min angle constraint: s = %g must be finite and > 0, epsilon = %g finite",
                            def->s, def->epsilon);
    int64_t nj = cs_design_njoints(d);
    if (nj < 1) return cs_error_set(err, CS_ERR_INVALID, "min angle constraint: the design has no joints");
    int64_t m = def->two_sided ? 2 * nj : nj;
    double *a = cs_malloc(sizeof(double) * 2 * (size_t)m), *w = a ? a + m : NULL;
    if (!a) return cs_error_set(err, CS_ERR_NOMEM, "min angle constraint: out of memory");
    angle_ctx c;
    cs_status st = angles_forward(d, q, &c, err);
    if (st == CS_OK) {
        st = angles_eval(&c, a, err);
        if (st == CS_OK) {
            if (alpha) memcpy(alpha, a, sizeof(double) * (size_t)nj);
            for (int64_t j = nj; j < m; ++j) a[j] = CS_PI - a[j - nj];
            *value = cs_soft_min(m, a, def->s, w) - def->epsilon;
            for (int64_t j = nj; j < m; ++j) w[j - nj] -= w[j]; /* ∂(π − α_j)/∂α_j = −1 */
            if (grad) st = angles_vjp(&c, d, q, w, grad, err);
        }
        ctx_free(&c);
    }
    cs_free(a);
    return st;
}
