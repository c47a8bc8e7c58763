/* Linkage energy, gradient and Hessian in the reduced variables, the average-angle change of
 * variables, and the cs_model for Newton (see include/cshell/linkage.h).
 *
 * With x(q) the full rod states (identity on the free variables, the joint map on the rest):
 *   g_q = Jᵀ g_x,   H_q = Jᵀ H_x J + Σ_k g_x,k ∇²x_k(q)   (only joint-controlled x_k are non-linear).
 * Per segment, the rod Hessian is assembled once on the rod's own pattern; entries between free
 * variables go straight to their precomputed positions in the global pattern, entries touching
 * a joint-controlled variable are pulled back through J into a small dense block over
 * [start joint (9) | end joint (9) | free variables coupled to a joint], which also receives the
 * second-order term, and the block is scattered into the global matrix.
 *
 * Average-angle variables (Appendix A.1): every plain opening angle α_k of an actuated joint is
 * a combination of at most three new variables (csi_lk_expand); gradients and Hessian blocks are
 * mapped through that sparse matrix A (g ← Aᵀ g, H ← Aᵀ H A), which adds O(n) non-zeros.
 *
 * Parallel assembly (cshell/linkage.h note): each evaluation is two loops over the segments: the
 * segments' own work (rod state, rod derivatives, joint maps, the pulled-back dense block, all in
 * the segment's scratch) shared by the team in contiguous blocks, then, on the calling thread,
 * their sums into the shared gradient and matrix in segment order: every global entry receives
 * the same additions in the same order as on one thread, hence bitwise equal results. The team
 * meets twice per evaluation (fork and join): an OpenMP ordered section per segment (the sums
 * in the team, in order) made every segment a hand-over between the threads, which on a loaded
 * machine (a descheduled thread) cost more than the assembly (nonuniform_linkage.obj over 60 s
 * against 12 s at a load of 11 on 2 cores). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#define CS_OMP(directive) _Pragma(#directive)
#else
#define CS_OMP(directive)
#endif

#include "geom/vec3.h"
#include "linkage/linkage_internal.h"
#include "rod/rod_internal.h"

/* ---------------------------------------------------------------------------------- */
/* Average-angle change of variables */

static int64_t alpha_slot(const cs_linkage *lk, int64_t k) { return CS_JV_N * lk->act[k] + CS_JV_ALPHA; }

int csi_lk_expand(const cs_linkage *lk, int64_t i, int64_t idx[3], double c[3])
{
    idx[0] = i, c[0] = 1;
    if (lk->nact == 0 || i >= CS_JV_N * lk->nj || i % CS_JV_N != CS_JV_ALPHA) return 1;
    int64_t k = lk->act_of_joint[i / CS_JV_N], n = lk->nact;
    if (k < 0) return 1;
    int64_t bar = alpha_slot(lk, n - 1);
    if (n == 1) return 1;                               /* α_0 = ᾱ */
    if (k == 0) {                                       /* α_0 = a_0 + ᾱ */
        idx[1] = bar, c[1] = 1;
        return 2;
    }
    if (k == n - 1) {                                   /* α_{n-1} = -a_{n-2} + ᾱ */
        idx[0] = alpha_slot(lk, n - 2), c[0] = -1;
        idx[1] = bar, c[1] = 1;
        return 2;
    }
    idx[1] = alpha_slot(lk, k - 1), c[1] = -1;          /* α_k = a_k - a_{k-1} + ᾱ */
    idx[2] = bar, c[2] = 1;
    return 3;
}

void csi_lk_to_plain(const cs_linkage *lk, const double *q, double *out)
{
    memcpy(out, q, sizeof(double) * (size_t)lk->nvars);
    for (int64_t k = 0; k < lk->nact; ++k) {
        int64_t idx[3];
        double c[3];
        int m = csi_lk_expand(lk, alpha_slot(lk, k), idx, c);
        double a = 0;
        for (int r = 0; r < m; ++r) a += c[r] * q[idx[r]];
        out[alpha_slot(lk, k)] = a;
    }
}

/* Inverse map: ᾱ = mean of the α_k, a_k = Σ_{i<=k} (α_i - ᾱ) (the sums telescope). */
void csi_lk_from_plain(const cs_linkage *lk, const double *qp, double *q)
{
    memcpy(q, qp, sizeof(double) * (size_t)lk->nvars);
    int64_t n = lk->nact;
    if (n == 0) return;
    double bar = 0;
    for (int64_t k = 0; k < n; ++k) bar += qp[alpha_slot(lk, k)];
    bar /= (double)n;
    double a = 0;
    for (int64_t k = 0; k + 1 < n; ++k) {
        a += qp[alpha_slot(lk, k)] - bar;
        q[alpha_slot(lk, k)] = a;
    }
    q[alpha_slot(lk, n - 1)] = bar;
}

/* g = Aᵀ gp (gradient in the current mode from the plain gradient). */
void csi_lk_gradient_from_plain(const cs_linkage *lk, const double *gp, double *g)
{
    memcpy(g, gp, sizeof(double) * (size_t)lk->nvars);
    for (int64_t k = 0; k < lk->nact; ++k) g[alpha_slot(lk, k)] = 0;
    for (int64_t k = 0; k < lk->nact; ++k) {
        int64_t idx[3];
        double c[3];
        int m = csi_lk_expand(lk, alpha_slot(lk, k), idx, c);
        for (int r = 0; r < m; ++r) g[idx[r]] += c[r] * gp[alpha_slot(lk, k)];
    }
}

/* ---------------------------------------------------------------------------------- */
/* Energy and gradient */

/* Threads of the team for an evaluation of lk (cshell/linkage.h "Parallel assembly"): the
 * asked-for count, at most OpenMP's limit for this thread and the number of segments. */
int csi_lk_team(const cs_linkage *lk)
{
    int64_t n = lk->threads;
#ifdef _OPENMP
    int limit = omp_get_max_threads();
    if (n > limit) n = limit;
#endif
    if (n > lk->ns) n = lk->ns;
    return n > 1 ? (int)n : 1;
}

double cs_linkage_energy(cs_linkage *lk, const double *q, cs_rod_energy_terms *terms)
{
    csi_lk_to_plain(lk, q, lk->qp);
    int nt = csi_lk_team(lk);
    (void)nt; /* (unused without OpenMP) */
    CS_OMP(omp parallel for schedule(static) num_threads(nt) if (nt > 1))
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        sg->ok = csi_lk_place(lk, lk->qp, s, sg->x);
        if (sg->ok) sg->energy = cs_rod_energy(sg->rod, sg->x, &sg->terms) + csi_lk_loads_segment(lk, s, sg->x, NULL);
    }
    /* the sums in segment order, up to the first degenerate segment */
    cs_rod_energy_terms sum = {0, 0, 0};
    double e = 0;
    for (int64_t s = 0; s < lk->ns; ++s) {
        const csi_lk_segment *sg = &lk->segs[s];
        if (!sg->ok) {
            e = INFINITY;
            sum.stretch = INFINITY;
            break;
        }
        e += sg->energy;
        sum.stretch += sg->terms.stretch, sum.bend += sg->terms.bend, sum.twist += sg->terms.twist;
    }
    if (terms) *terms = sum;
    e += csi_lk_attraction(lk, q, NULL, NULL);
    lk->finite_known = isfinite(e);
    if (lk->finite_known) memcpy(lk->finite_q, q, sizeof(double) * (size_t)lk->nvars);
    return e;
}

/* The external joint potential at q (joint positions are plain variables in both modes); +inf
 * when it fails. */
static double joint_potential(const cs_linkage *lk, const double *q, double *g, cs_sparse *h)
{
    if (!lk->potential.eval) return 0.0;
    int64_t nj = lk->nj;
    double *x = lk->pot_x, *gx = x + 3 * nj, *hx = gx + 3 * nj, e = 0;
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 3; ++c) x[3 * j + c] = q[CS_JV_N * j + CS_JV_P + c];
    if (g) memset(gx, 0, sizeof(double) * 3 * (size_t)nj);
    if (h) memset(hx, 0, sizeof(double) * 9 * (size_t)nj);
    if (lk->potential.eval(lk->potential.ctx, x, &e, g ? gx : NULL, h ? hx : NULL, NULL) != CS_OK || !isfinite(e))
        return INFINITY;
    for (int64_t j = 0; j < nj; ++j) {
        int64_t i0 = CS_JV_N * j + CS_JV_P;
        for (int a = 0; a < 3; ++a) {
            if (g) g[i0 + a] += gx[3 * j + a];
            for (int b = a; b < 3 && h; ++b) cs_sparse_add(h, i0 + a, i0 + b, hx[9 * j + 3 * a + b]);
        }
    }
    return e;
}

cs_status cs_linkage_set_joint_potential(cs_linkage *lk, const cs_joint_potential *pot, cs_error *err)
{
    if (!lk) return cs_error_set(err, CS_ERR_INVALID, "joint potential: NULL linkage");
    if (pot && !pot->eval) return cs_error_set(err, CS_ERR_INVALID, "joint potential: no eval callback");
    if (pot && !lk->pot_x && !(lk->pot_x = cs_malloc(sizeof(double) * 15 * (size_t)lk->nj)))
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    lk->potential = pot ? *pot : (cs_joint_potential){NULL, NULL};
    lk->finite_known = false;
    return CS_OK;
}

/* E_attr = ½ k Σ_j |p_j − p̂_j|² plus the external joint potential, the loads' and the cables' terms in q. */
double csi_lk_attraction(const cs_linkage *lk, const double *q, double *g, cs_sparse *h)
{
    double e = joint_potential(lk, q, g, h) + csi_lk_loads_q(lk, q, g, h) + csi_lk_cables_q(lk, q, g, h);
    if (!(lk->attract_k > 0)) return e;
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int c = 0; c < 3; ++c) {
            int64_t i = CS_JV_N * j + CS_JV_P + c;
            double d = q[i] - lk->attract_target[3 * j + c];
            e += 0.5 * lk->attract_k * d * d;
            if (g) g[i] += lk->attract_k * d;
            if (h) cs_sparse_add(h, i, i, lk->attract_k);
        }
    return e;
}

double cs_linkage_stiffness_volume(const cs_linkage *lk)
{
    double yv = 0;
    for (int64_t s = 0; s < lk->ns; ++s) {
        const cs_rod *rod = lk->segs[s].rod;
        const double *lb = cs_rod_rest_lengths(rod);
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) yv += cs_rod_edge(rod, e)->EA * lb[e];
    }
    return yv;
}

cs_status cs_linkage_set_attraction(cs_linkage *lk, double weight, const double *targets, cs_error *err)
{
    if (!lk || !isfinite(weight) || weight < 0)
        return cs_error_set(err, CS_ERR_INVALID, "linkage attraction: weight must be finite and >= 0");
    if (targets && !cs_all_finite(targets, 3 * (size_t)lk->nj))
        return cs_error_set(err, CS_ERR_INVALID, "linkage attraction: targets contain NaN or Inf");
    if (weight == 0) {
        lk->attract_k = 0;
        return CS_OK;
    }
    if (!lk->attract_target && !(lk->attract_target = cs_malloc(sizeof(double) * 3 * (size_t)lk->nj)))
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    /* Scale of the thesis' non-dimensionalized objective E/(Y V0) + w T, T = |x − x̂|²/(2 l0²)
     * (Appendix A.2): k = w Y V0 / l0², with Y V0 = Σ EA l̄ over the rod edges. */
    double yv = cs_linkage_stiffness_volume(lk), lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int c = 0; c < 3; ++c) {
            double v = targets ? targets[3 * j + c] : lk->q[CS_JV_N * j + CS_JV_P + c];
            lk->attract_target[3 * j + c] = v;
            lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
        }
    double l0sq = 0;
    for (int c = 0; c < 3; ++c) l0sq += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    if (!(l0sq > 0)) return cs_error_set(err, CS_ERR_INVALID, "linkage attraction: joints span no length");
    lk->attract_k = weight * yv / l0sq;
    return CS_OK;
}

/* Derivatives are only implemented at ω = 0 (accepted states, joint.h). */
cs_status csi_lk_check_accepted(const cs_linkage *lk, const double *q, cs_error *err)
{
    for (int64_t j = 0; j < lk->nj; ++j) {
        const double *w = q + CS_JV_N * j + CS_JV_OMEGA;
        if (w[0] != 0 || w[1] != 0 || w[2] != 0)
            return cs_error_set(err, CS_ERR_INVALID,
                                "linkage derivatives need an accepted state (joint %lld has ω != 0; call "
                                "cs_linkage_set_state first)", (long long)j);
    }
    return CS_OK;
}

void csi_lk_pull_back(const cs_linkage *lk, const csi_lk_segment *sg, double (*J)[CS_JOINT_END_NX][CS_JV_N],
                      const double *v, double *gp)
{
    for (int64_t a = 0; a < sg->nx; ++a)
        if (sg->map[a] >= 0) gp[sg->map[a]] += v[a];
    for (int k = 0; k < 2; ++k) {
        int64_t j = sg->joint[k];
        if (j < 0) continue;
        double Jk[CS_JOINT_END_NX][CS_JV_N];
        int64_t idx[CS_JOINT_END_NX];
        csi_joint_end_indices(&sg->end[k], sg->rod, idx);
        if (!J) csi_joint_end_derivatives(&lk->joints[j], lk->qp + CS_JV_N * j, &sg->end[k], Jk, NULL, NULL);
        const double(*Jr)[CS_JV_N] = J ? J[k] : Jk;
        for (int r = 0; r < CS_JOINT_END_NX; ++r)
            for (int u = 0; u < CS_JV_N; ++u) gp[CS_JV_N * j + u] += Jr[r][u] * v[idx[r]];
    }
}

bool csi_lk_end_map(const cs_linkage *lk, const csi_lk_segment *sg, int k, int64_t idx[CS_JOINT_END_NX],
                    double J[CS_JOINT_END_NX][CS_JV_N])
{
    int64_t j = sg->joint[k];
    if (j < 0) return false;
    csi_joint_end_indices(&sg->end[k], sg->rod, idx);
    csi_joint_end_derivatives(&lk->joints[j], lk->qp + CS_JV_N * j, &sg->end[k], J, NULL, NULL);
    return true;
}

void csi_lk_push_forward(const cs_linkage *lk, const csi_lk_segment *sg, const double *dqp, double *dx)
{
    for (int64_t a = 0; a < sg->nx; ++a) dx[a] = sg->map[a] >= 0 ? dqp[sg->map[a]] : 0.0;
    for (int k = 0; k < 2; ++k) {
        double Jk[CS_JOINT_END_NX][CS_JV_N];
        int64_t idx[CS_JOINT_END_NX], j = sg->joint[k];
        if (!csi_lk_end_map(lk, sg, k, idx, Jk)) continue;
        for (int r = 0; r < CS_JOINT_END_NX; ++r) {
            double acc = 0;
            for (int u = 0; u < CS_JV_N; ++u) acc += Jk[r][u] * dqp[CS_JV_N * j + u];
            dx[idx[r]] = acc;
        }
    }
}

/* g = the gradient from its plain accumulation gp (after every segment). */
static cs_status finish_gradient(cs_linkage *lk, const double *q, const double *gp, double *g, cs_error *err)
{
    if (!cs_all_finite(gp, (size_t)lk->nvars))
        return cs_error_set(err, CS_ERR_NUMERIC, "linkage gradient is not finite");
    csi_lk_gradient_from_plain(lk, gp, g);
    csi_lk_attraction(lk, q, g, NULL);
    return CS_OK;
}

/* The error of the first degenerate segment in the ordered sums, bad. */
static cs_status degenerate(int64_t bad, cs_error *err)
{
    return cs_error_set(err, CS_ERR_NUMERIC, "segment %lld: degenerate joint edge", (long long)bad);
}

/* Segment s's own part of the gradient: its rod state, rod-space gradient and joint maps. */
static void segment_gradient(cs_linkage *lk, int64_t s)
{
    csi_lk_segment *sg = &lk->segs[s];
    if (!(sg->ok = csi_lk_place(lk, lk->qp, s, sg->x))) return;
    memset(sg->g, 0, sizeof(double) * (size_t)sg->nx);
    cs_rod_gradient_add(sg->rod, sg->x, sg->g);
    csi_lk_loads_segment(lk, s, sg->x, sg->g);
    int64_t idx[CS_JOINT_END_NX];
    for (int k = 0; k < 2; ++k) csi_lk_end_map(lk, sg, k, idx, sg->J[k]);
}

cs_status cs_linkage_gradient(cs_linkage *lk, const double *q, double *g, cs_error *err)
{
    if (!lk || !q || !g) return cs_error_set(err, CS_ERR_INVALID, "linkage gradient: NULL argument");
    cs_status st = csi_lk_check_accepted(lk, q, err);
    if (st != CS_OK) return st;
    csi_lk_to_plain(lk, q, lk->qp);
    double *gp = lk->gp;
    memset(gp, 0, sizeof(double) * (size_t)lk->nvars);
    int nt = csi_lk_team(lk);
    (void)nt;
    CS_OMP(omp parallel for schedule(static) num_threads(nt) if (nt > 1))
    for (int64_t s = 0; s < lk->ns; ++s) segment_gradient(lk, s);
    for (int64_t s = 0; s < lk->ns; ++s) { /* the sums, in segment order */
        csi_lk_segment *sg = &lk->segs[s];
        if (!sg->ok) return degenerate(s, err);
        csi_lk_pull_back(lk, sg, sg->J, sg->g, gp);
    }
    return finish_gradient(lk, q, gp, g, err);
}

/* Largest |d| over the position variables (joint positions and free rod vertices). */
static double max_position_step(const cs_linkage *lk, const double *d)
{
    double m = 0.0;
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int c = 0; c < 3; ++c) m = fmax(m, fabs(d[CS_JV_N * j + CS_JV_P + c]));
    for (int64_t s = 0; s < lk->ns; ++s) {
        const csi_lk_segment *sg = &lk->segs[s];
        for (int64_t a = 0; a < 3 * cs_rod_nvertices(sg->rod); ++a)
            if (sg->map[a] >= 0) m = fmax(m, fabs(d[sg->map[a]]));
    }
    return m;
}

static double mean_rest_edge(const cs_linkage *lk)
{
    double sum = 0.0;
    int64_t ne = 0;
    for (int64_t s = 0; s < lk->ns; ++s) {
        const cs_rod *r = lk->segs[s].rod;
        const double *l = cs_rod_rest_lengths(r);
        for (int64_t e = 0; e < cs_rod_nedges(r); ++e) sum += l[e], ++ne;
    }
    return ne > 0 ? sum / (double)ne : 1.0;
}

cs_status cs_linkage_gradient_curvature(cs_linkage *lk, const double *q, const double *g, const double *d,
                                        double *out, cs_error *err)
{
    if (!lk || !q || !d || !out) return cs_error_set(err, CS_ERR_INVALID, "linkage curvature: NULL argument");
    int64_t n = lk->nvars;
    if (!cs_all_finite(d, (size_t)n)) return cs_error_set(err, CS_ERR_INVALID, "linkage curvature: d is not finite");
    if (memcmp(q, lk->q, sizeof(double) * (size_t)n) != 0)
        return cs_error_set(err, CS_ERR_INVALID, "linkage curvature: q must be the accepted state");
    cs_status st = CS_OK;
    double dmax = max_position_step(lk, d);
    double eps = dmax > 0 ? fmin(1.0, 1e-3 * mean_rest_edge(lk) / dmax) : 1.0;
    double *qt = cs_malloc(sizeof(double) * (size_t)(2 * n + csi_lk_snapshot_size(lk))), *gt = qt + n, *snap = gt + n;
    if (!qt) return cs_error_set(err, CS_ERR_NOMEM, "linkage curvature: out of memory");
    csi_lk_snapshot_save(lk, snap);
    if (g) memcpy(out, g, sizeof(double) * (size_t)n);
    else st = cs_linkage_gradient(lk, q, out, err);
    for (int64_t i = 0; i < n && st == CS_OK; ++i) out[i] *= -2.0;
    for (int side = 0; side < 2 && st == CS_OK; ++side) {
        for (int64_t i = 0; i < n; ++i) qt[i] = q[i] + (side ? -eps : eps) * d[i];
        st = cs_linkage_set_state(lk, qt, err);
        if (st == CS_OK) st = cs_linkage_gradient(lk, qt, gt, err);
        for (int64_t i = 0; i < n && st == CS_OK; ++i) out[i] += gt[i];
        csi_lk_snapshot_restore(lk, snap, qt);
    }
    for (int64_t i = 0; i < n && st == CS_OK; ++i) out[i] /= eps * eps;
    cs_free(qt);
    return st;
}

cs_status cs_linkage_torque(cs_linkage *lk, const double *q, double *tau, cs_error *err)
{
    if (!lk || !q || !tau) return cs_error_set(err, CS_ERR_INVALID, "linkage torque: NULL argument");
    if (lk->nact == 0)
        return cs_error_set(err, CS_ERR_INVALID, "linkage torque needs the average-angle variables");
    double *g = cs_malloc(sizeof(double) * (size_t)lk->nvars);
    if (!g) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = cs_linkage_gradient(lk, q, g, err);
    if (st == CS_OK) *tau = g[cs_linkage_average_angle_index(lk)];
    cs_free(g);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Hessian pattern */

typedef struct pair_list {
    int64_t n, cap;
    int64_t *r, *c;
} pair_list;

static bool pairs_push(pair_list *p, int64_t r, int64_t c)
{
    if (p->n == p->cap) {
        int64_t cap = p->cap ? 2 * p->cap : 1024;
        int64_t *nr = cs_realloc(p->r, sizeof(int64_t) * (size_t)cap);
        if (nr) p->r = nr;
        int64_t *nc = cs_realloc(p->c, sizeof(int64_t) * (size_t)cap);
        if (nc) p->c = nc;
        if (!nr || !nc) return false;
        p->cap = cap;
    }
    p->r[p->n] = r, p->c[p->n] = c, ++p->n;
    return true;
}

/* z entries that rod variable a of segment sg feeds (the joint block of its end, or its own
 * near-free entry); returns their number. */
static int z_support(const csi_lk_segment *sg, int64_t a, int64_t *z)
{
    if (sg->ctrl[a] >= 0) {
        int k = sg->ctrl[a] / CS_JOINT_END_NX;
        for (int u = 0; u < CS_JV_N; ++u) z[u] = sg->zoff[k] + u;
        return CS_JV_N;
    }
    if (sg->zloc[a] >= 0) {
        z[0] = sg->zloc[a];
        return 1;
    }
    return 0;
}

/* The rod variables of entries touching a joint-controlled variable and their dense scratch
 * (pull_back). */
static cs_status pullback_tables(csi_lk_segment *sg, cs_error *err)
{
    const cs_sparse *hl = sg->hl;
    sg->lidx = cs_malloc(sizeof(int64_t) * (size_t)sg->nx);
    if (!sg->lidx) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t a = 0; a < sg->nx; ++a) sg->lidx[a] = -1;
    sg->nl = 0;
    for (int64_t jc = 0; jc < hl->n; ++jc)
        for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p) {
            int64_t i = hl->rowind[p];
            if (sg->ctrl[i] < 0 && sg->ctrl[jc] < 0) continue;
            if (sg->lidx[i] < 0) sg->lidx[i] = sg->nl++;
            if (sg->lidx[jc] < 0) sg->lidx[jc] = sg->nl++;
        }
    size_t nl = (size_t)(sg->nl > 0 ? sg->nl : 1);
    sg->lvar = cs_malloc(sizeof(int64_t) * nl);
    sg->wl = cs_calloc(nl * nl, sizeof(double)); /* kept zero between assemblies (clear_wl) */
    sg->ml = cs_malloc(sizeof(double) * nl * (size_t)(sg->nz > 0 ? sg->nz : 1));
    if (!sg->lvar || !sg->wl || !sg->ml) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t a = 0; a < sg->nx; ++a)
        if (sg->lidx[a] >= 0) sg->lvar[sg->lidx[a]] = a;
    return CS_OK;
}

/* Dense-block layout of one segment and its structurally non-zero pairs. */
static cs_status segment_tables(csi_lk_segment *sg, cs_error *err)
{
    sg->hl = cs_rod_hessian_pattern(sg->rod, err);
    if (!sg->hl) return err ? err->status : CS_ERR_NOMEM;
    const cs_sparse *hl = sg->hl;
    sg->zloc = cs_malloc(sizeof(int64_t) * (size_t)sg->nx);
    sg->pos = cs_malloc(sizeof(int64_t) * (size_t)(hl->nnz > 0 ? hl->nnz : 1));
    sg->rpos = cs_malloc(sizeof(int64_t) * (size_t)(csi_rod_hessian_npos(sg->rod) + 1));
    if (!sg->zloc || !sg->pos || !sg->rpos) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    csi_rod_hessian_positions(sg->rod, NULL, hl, sg->rpos);
    for (int64_t a = 0; a < sg->nx; ++a) sg->zloc[a] = -1;
    sg->nz = 0;
    for (int k = 0; k < 2; ++k) {
        sg->zoff[k] = sg->joint[k] >= 0 ? sg->nz : -1;
        if (sg->joint[k] >= 0) sg->nz += CS_JV_N;
    }
    for (int64_t jc = 0; jc < hl->n; ++jc)
        for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p) {
            int64_t i = hl->rowind[p];
            bool ci = sg->ctrl[i] >= 0, cj = sg->ctrl[jc] >= 0;
            if (ci && !cj && sg->zloc[jc] < 0) sg->zloc[jc] = sg->nz++;
            if (cj && !ci && sg->zloc[i] < 0) sg->zloc[i] = sg->nz++;
        }
    int64_t nz = sg->nz;
    sg->zidx = cs_malloc(sizeof(int64_t) * (size_t)nz);
    sg->dense = cs_calloc((size_t)(nz * nz), sizeof(double)); /* kept zero between assemblies */
    bool *mark = cs_calloc((size_t)(nz * nz), sizeof(bool));
    if (!sg->zidx || !sg->dense || !mark) {
        cs_free(mark);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int k = 0; k < 2; ++k)
        if (sg->joint[k] >= 0)
            for (int u = 0; u < CS_JV_N; ++u) {
                sg->zidx[sg->zoff[k] + u] = CS_JV_N * sg->joint[k] + u;
                for (int v = 0; v < CS_JV_N; ++v) mark[(sg->zoff[k] + u) * nz + sg->zoff[k] + v] = true;
            }
    for (int64_t a = 0; a < sg->nx; ++a)
        if (sg->zloc[a] >= 0) sg->zidx[sg->zloc[a]] = sg->map[a];
    for (int64_t jc = 0; jc < hl->n; ++jc)
        for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p) {
            int64_t i = hl->rowind[p];
            if (sg->ctrl[i] < 0 && sg->ctrl[jc] < 0) continue;
            int64_t zi[CS_JV_N], zj[CS_JV_N];
            int ni = z_support(sg, i, zi), nj = z_support(sg, jc, zj);
            for (int a = 0; a < ni; ++a)
                for (int b = 0; b < nj; ++b) mark[zi[a] * nz + zj[b]] = mark[zj[b] * nz + zi[a]] = true;
        }
    for (int k = 0; k < 2; ++k) /* each joint's own block (the joint terms of the Hessian) */
        if (sg->joint[k] >= 0)
            for (int u = 0; u < CS_JV_N; ++u)
                for (int v = 0; v < CS_JV_N; ++v) mark[(sg->zoff[k] + u) * nz + sg->zoff[k] + v] = true;
    sg->npairs = 0;
    for (int64_t a = 0; a < nz; ++a)
        for (int64_t b = a; b < nz; ++b) sg->npairs += mark[a * nz + b];
    sg->pair = cs_malloc(sizeof(int32_t) * 2 * (size_t)(sg->npairs > 0 ? sg->npairs : 1));
    sg->prow = cs_calloc((size_t)(nz + 1), sizeof(int64_t));
    if (!sg->pair || !sg->prow) {
        cs_free(mark);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    int64_t n = 0;
    for (int64_t a = 0; a < nz; ++a)
        for (int64_t b = a; b < nz; ++b)
            if (mark[a * nz + b]) sg->pair[2 * n] = (int32_t)a, sg->pair[2 * n + 1] = (int32_t)b, ++n;
    for (int64_t k = 0; k < sg->npairs; ++k) sg->prow[sg->pair[2 * k] + 1]++;
    for (int64_t a = 0; a < nz; ++a) sg->prow[a + 1] += sg->prow[a];
    cs_free(mark);
    return pullback_tables(sg, err);
}

/* Positions and coefficients of the dense block's scatter through the average-angle expansion
 * (the entries, in the order, of scatter_dense's former cs_sparse_add calls). */
static cs_status scatter_tables(const cs_linkage *lk, csi_lk_segment *sg, cs_error *err)
{
    size_t cap = (size_t)(sg->npairs > 0 ? sg->npairs : 1);
    cs_free(sg->scnt), cs_free(sg->spos), cs_free(sg->scoef); /* a rebuilt pattern */
    sg->scnt = cs_malloc(cap * sizeof *sg->scnt);
    sg->spos = cs_malloc(9 * cap * sizeof *sg->spos);
    sg->scoef = cs_malloc(9 * cap * sizeof *sg->scoef);
    if (!sg->scnt || !sg->spos || !sg->scoef) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    int64_t m = 0;
    for (int64_t k = 0; k < sg->npairs; ++k) {
        int64_t a = sg->pair[2 * k], b = sg->pair[2 * k + 1], ia[3], ib[3], m0 = m;
        double ca[3], cb[3];
        int na = csi_lk_expand(lk, sg->zidx[a], ia, ca);
#define CS_PUSH(i, j, c) (sg->spos[m] = cs_sparse_find(lk->pattern, (i), (j)), sg->scoef[m] = (c), ++m)
        if (a != b) {
            int nb = csi_lk_expand(lk, sg->zidx[b], ib, cb);
            for (int r = 0; r < na; ++r)
                for (int c = 0; c < nb; ++c) CS_PUSH(ia[r], ib[c], (ia[r] == ib[c] ? 2 : 1) * ca[r] * cb[c]);
        } else {
            for (int r = 0; r < na; ++r) {
                CS_PUSH(ia[r], ia[r], ca[r] * ca[r]);
                for (int c = r + 1; c < na; ++c) CS_PUSH(ia[r], ia[c], (ia[r] == ia[c] ? 2 : 1) * ca[r] * ca[c]);
            }
        }
#undef CS_PUSH
        sg->scnt[k] = (int8_t)(m - m0);
    }
    for (int64_t k = 0; k < m; ++k)
        if (sg->spos[k] < 0) return cs_error_set(err, CS_ERR_INVALID, "linkage: scatter entry outside the pattern");
    return CS_OK;
}

/* The pattern from the segments' tables and the cables' blocks, and every position into it. */
static cs_status assemble_pattern(cs_linkage *lk, cs_error *err)
{
    pair_list pl = {0, 0, NULL, NULL};
    cs_status st = CS_OK;
    bool ok = true;
    for (int64_t s = 0; s < lk->ns && ok; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        const cs_sparse *hl = sg->hl;
        for (int64_t jc = 0; jc < hl->n; ++jc)
            for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p) {
                int64_t i = hl->rowind[p];
                if (sg->map[i] >= 0 && sg->map[jc] >= 0) ok = ok && pairs_push(&pl, sg->map[i], sg->map[jc]);
            }
        for (int64_t k = 0; k < sg->npairs; ++k) {
            int64_t ia[3], ib[3];
            double ca[3], cb[3];
            int na = csi_lk_expand(lk, sg->zidx[sg->pair[2 * k]], ia, ca);
            int nb = csi_lk_expand(lk, sg->zidx[sg->pair[2 * k + 1]], ib, cb);
            for (int r = 0; r < na; ++r)
                for (int c = 0; c < nb; ++c) ok = ok && pairs_push(&pl, ia[r], ib[c]);
            for (int r = 0; r < na; ++r) /* pairs within one expansion (a == b) */
                for (int c = r + 1; c < na; ++c) ok = ok && pairs_push(&pl, ia[r], ia[c]);
        }
    }
    int64_t nc = csi_lk_cables_pairs(lk, NULL, NULL);
    for (int64_t k = 0; k < nc && ok; ++k) ok = pairs_push(&pl, 0, 0); /* room, filled below */
    if (ok && nc > 0) csi_lk_cables_pairs(lk, pl.r + pl.n - nc, pl.c + pl.n - nc);
    if (!ok) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory building the linkage Hessian pattern");
    cs_sparse *pattern = NULL;
    if (st == CS_OK && !(pattern = cs_sparse_create(lk->nvars, pl.n, pl.r, pl.c, err)))
        st = err ? err->status : CS_ERR_NOMEM;
    cs_free(pl.r), cs_free(pl.c);
    if (st != CS_OK) return st;
    cs_sparse_destroy(&lk->pattern);
    lk->pattern = pattern;
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        const cs_sparse *hl = sg->hl;
        for (int64_t jc = 0; jc < hl->n; ++jc)
            for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p) {
                int64_t i = hl->rowind[p];
                sg->pos[p] = (sg->map[i] >= 0 && sg->map[jc] >= 0)
                                 ? cs_sparse_find(lk->pattern, sg->map[i], sg->map[jc])
                                 : -1;
            }
        if ((st = scatter_tables(lk, sg, err)) != CS_OK) return st;
    }
    return CS_OK;
}

cs_status csi_lk_build_pattern(cs_linkage *lk, cs_error *err)
{
    for (int64_t s = 0; s < lk->ns; ++s) {
        cs_status st = segment_tables(&lk->segs[s], err);
        if (st != CS_OK) return st;
    }
    return assemble_pattern(lk, err);
}

cs_status csi_lk_rebuild_pattern(cs_linkage *lk, cs_error *err) { return assemble_pattern(lk, err); }

cs_sparse *cs_linkage_hessian_pattern(const cs_linkage *lk, cs_error *err)
{
    if (!lk) {
        cs_error_set(err, CS_ERR_INVALID, "linkage is NULL");
        return NULL;
    }
    return cs_sparse_clone(lk->pattern, err);
}

/* ---------------------------------------------------------------------------------- */
/* Hessian values */


/* Scatter the dense block of a segment through the average-angle expansion: H += Aᵀ D A
 * (positions and coefficients from scatter_tables; h NULL: none), and zero the block again: only its pairs
 * are ever written (pull_back, the joint terms), so no assembly has to clear all of it. */
static void scatter_dense(const csi_lk_segment *sg, cs_sparse *h)
{
    int64_t nz = sg->nz, m = 0;
    for (int64_t k = 0; k < sg->npairs; ++k) {
        int64_t a = sg->pair[2 * k], b = sg->pair[2 * k + 1], cnt = sg->scnt[k];
        double val = sg->dense[a * nz + b];
        sg->dense[a * nz + b] = 0.0;
        if (val != 0 && h)
            for (int64_t e = 0; e < cnt; ++e) h->values[sg->spos[m + e]] += sg->scoef[m + e] * val;
        m += cnt;
    }
}

/* Zero wl where the assembly wrote it (the rod Hessian entries that touch a joint). */
static void clear_wl(csi_lk_segment *sg)
{
    const cs_sparse *hl = sg->hl;
    int64_t nl = sg->nl;
    for (int64_t jc = 0; jc < hl->n; ++jc)
        for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p)
            if (sg->pos[p] < 0) {
                int64_t li = sg->lidx[hl->rowind[p]], lj = sg->lidx[jc];
                sg->wl[li * nl + lj] = sg->wl[lj * nl + li] = 0.0;
            }
}

/* Row `row` of D += c m at that row's pairs (the only entries scatter_dense reads). */
static void add_pair_row(const csi_lk_segment *sg, double *D, int64_t row, double c, const double *m)
{
    double *d = D + row * sg->nz;
    for (int64_t p = sg->prow[row]; p < sg->prow[row + 1]; ++p) d[sg->pair[2 * p + 1]] += c * m[sg->pair[2 * p + 1]];
}

/* D += Tᵀ wl T: the joint-touching part of the rod Hessian pulled back to the dense block z
 * (Jᵀ H_x J of the header note). Row a of T is row r of end k's joint map J_k (columns of that
 * joint's block) for a variable the joint controls, else the unit row of its z entry. */
static void pull_back(const csi_lk_segment *sg, double J[2][CS_JOINT_END_NX][CS_JV_N], double *D)
{
    const int64_t nl = sg->nl, nz = sg->nz;
    double *M = sg->ml;
    for (int64_t la = 0; la < nl; ++la) { /* M = wl T, every entry written: */
        const double *w = sg->wl + la * nl;
        double *m = M + la * nz;
        for (int k = 0; k < 2; ++k)
            if (sg->zoff[k] >= 0) memset(m + sg->zoff[k], 0, sizeof(double) * CS_JV_N);
        for (int64_t lb = 0; lb < nl; ++lb) {
            double v = w[lb];
            int64_t b = sg->lvar[lb];
            if (sg->ctrl[b] < 0) { /* the free columns of z are exactly the free variables of l */
                m[sg->zloc[b]] = v;
                continue;
            }
            if (v == 0) continue;
            const double *jr = J[sg->ctrl[b] / CS_JOINT_END_NX][sg->ctrl[b] % CS_JOINT_END_NX];
            double *mz = m + sg->zoff[sg->ctrl[b] / CS_JOINT_END_NX];
            for (int u = 0; u < CS_JV_N; ++u) mz[u] += v * jr[u];
        }
    }
    for (int64_t la = 0; la < nl; ++la) { /* D += Tᵀ M */
        int64_t a = sg->lvar[la];
        const double *m = M + la * nz;
        if (sg->ctrl[a] < 0) {
            add_pair_row(sg, D, sg->zloc[a], 1.0, m);
            continue;
        }
        int k = sg->ctrl[a] / CS_JOINT_END_NX;
        const double *jr = J[k][sg->ctrl[a] % CS_JOINT_END_NX];
        for (int u = 0; u < CS_JV_N; ++u)
            if (jr[u] != 0) add_pair_row(sg, D, sg->zoff[k] + u, jr[u], m);
    }
}

/* Segment s's own part of the Hessian (and its rod-space gradient): the rod Hessian on its
 * pattern, the joint maps with their second-order term, and the joint-touching entries pulled
 * back into the dense block, all in the segment's scratch. */
static void segment_hessian(cs_linkage *lk, int64_t s)
{
    csi_lk_segment *sg = &lk->segs[s];
    if (!(sg->ok = csi_lk_place(lk, lk->qp, s, sg->x))) return;
    cs_sparse *hl = sg->hl;
    cs_sparse_zero(hl);
    memset(sg->g, 0, sizeof(double) * (size_t)sg->nx);
    csi_rod_hessian_gradient_add_at(sg->rod, sg->x, sg->rpos, hl->values, sg->g);
    csi_lk_loads_segment(lk, s, sg->x, sg->g); /* its joint-map curvature term comes with W below */
    int64_t nz = sg->nz;
    double *D = sg->dense; /* zero, and only its pairs are written */
    for (int k = 0; k < 2; ++k) {
        int64_t j = sg->joint[k];
        if (j < 0) continue;
        int64_t idx[CS_JOINT_END_NX];
        double w[CS_JOINT_END_NX], W[CS_JV_N][CS_JV_N];
        memset(W, 0, sizeof W);
        csi_joint_end_indices(&sg->end[k], sg->rod, idx);
        for (int r = 0; r < CS_JOINT_END_NX; ++r) w[r] = sg->g[idx[r]];
        csi_joint_end_derivatives(&lk->joints[j], lk->qp + CS_JV_N * j, &sg->end[k], sg->J[k], w, W);
        for (int u = 0; u < CS_JV_N; ++u) /* upper triangle: the joint block's pairs */
            for (int v = u; v < CS_JV_N; ++v) D[(sg->zoff[k] + u) * nz + sg->zoff[k] + v] += W[u][v];
    }
    /* Entries touching a joint go to wl (both triangles; zero outside them); the rest go straight
     * to H in segment_sum. */
    int64_t nl = sg->nl;
    for (int64_t jc = 0; jc < hl->n; ++jc)
        for (int64_t p = hl->colptr[jc]; p < hl->colptr[jc + 1]; ++p) {
            if (sg->pos[p] >= 0) continue;
            double v = hl->values[p];
            int64_t li = sg->lidx[hl->rowind[p]], lj = sg->lidx[jc];
            sg->wl[li * nl + lj] += v;
            if (li != lj) sg->wl[lj * nl + li] += v;
        }
    pull_back(sg, sg->J, sg->dense);
    clear_wl(sg);
}

/* Segment s's sums into h and, when gp is not NULL, its gradient into gp (plain variables):
 * the free-free rod entries, then the dense block (zeroed again, as it is when h is NULL). */
static void segment_sum(cs_linkage *lk, int64_t s, cs_sparse *h, double *gp)
{
    csi_lk_segment *sg = &lk->segs[s];
    if (h) {
        const cs_sparse *hl = sg->hl;
        for (int64_t p = 0; p < hl->nnz; ++p)
            if (sg->pos[p] >= 0) h->values[sg->pos[p]] += hl->values[p];
    }
    if (gp) csi_lk_pull_back(lk, sg, sg->J, sg->g, gp);
    scatter_dense(sg, h);
}

/* h += the Hessian at the accepted q (h has the linkage's pattern) and, when g is not NULL,
 * g = the gradient there: the rod stencils' fused walk computes it anyway (bitwise as
 * cs_linkage_gradient). */
static cs_status hessian_add(cs_linkage *lk, const double *q, cs_sparse *h, double *g, cs_error *err)
{
    cs_status st = csi_lk_check_accepted(lk, q, err);
    if (st != CS_OK) return st;
    csi_lk_to_plain(lk, q, lk->qp);
    if (g) memset(lk->gp, 0, sizeof(double) * (size_t)lk->nvars);
    int64_t bad = -1;
    int nt = csi_lk_team(lk);
    (void)nt;
    CS_OMP(omp parallel for schedule(static) num_threads(nt) if (nt > 1))
    for (int64_t s = 0; s < lk->ns; ++s) segment_hessian(lk, s);
    for (int64_t s = 0; s < lk->ns; ++s) { /* the sums, in segment order */
        if (!lk->segs[s].ok && bad < 0) bad = s;
        if (lk->segs[s].ok) /* after a failure, only the dense blocks are cleared */
            segment_sum(lk, s, bad < 0 ? h : NULL, bad < 0 && g ? lk->gp : NULL);
    }
    if (bad >= 0) return degenerate(bad, err);
    csi_lk_attraction(lk, q, NULL, h);
    if (!cs_all_finite(h->values, (size_t)h->nnz))
        return cs_error_set(err, CS_ERR_NUMERIC, "linkage Hessian is not finite");
    return g ? finish_gradient(lk, q, lk->gp, g, err) : CS_OK;
}

cs_status cs_linkage_hessian(cs_linkage *lk, const double *q, cs_sparse *h, cs_error *err)
{
    if (!lk || !q || !h) return cs_error_set(err, CS_ERR_INVALID, "linkage Hessian: NULL argument");
    if (h->n != lk->nvars || h->nnz != lk->pattern->nnz)
        return cs_error_set(err, CS_ERR_INVALID, "linkage Hessian: matrix does not have the linkage's pattern");
    cs_sparse_zero(h);
    return hessian_add(lk, q, h, NULL, err);
}

/* ---------------------------------------------------------------------------------- */
/* Model for Newton */

/* The model's variables are q but for the joint positions of tilted sliding supports, which are
 * charts around the accepted state (cshell/linkage_loads.h design note; loads.c): x itself
 * without them, else its plain point in scratch k. */
static const double *plain_point(cs_linkage *lk, const double *x, int k)
{
    double *q = csi_lk_chart_scratch(lk, k);
    if (!q) return x;
    csi_lk_chart_to_plain(lk, x, q);
    return q;
}

static cs_status model_energy(void *ctx, const double *x, double *e, cs_error *err)
{
    (void)err;
    *e = cs_linkage_energy(ctx, plain_point(ctx, x, 0), NULL);
    return CS_OK;
}

static cs_status model_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    cs_status st = cs_linkage_gradient(ctx, plain_point(ctx, x, 0), g, err);
    if (st == CS_OK) csi_lk_chart_gradient(ctx, g);
    return st;
}

/* The solver hands over h already zeroed (newton.h), so a second clearing is saved. */
static cs_status model_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    cs_status st = hessian_add(ctx, plain_point(ctx, x, 0), h, NULL, err);
    if (st == CS_OK) csi_lk_chart_hessian(ctx, h);
    return st;
}

static cs_status model_gradient_hessian(void *ctx, const double *x, double *g, cs_sparse *h, cs_error *err)
{
    cs_status st = hessian_add(ctx, plain_point(ctx, x, 0), h, g, err);
    if (st == CS_OK) csi_lk_chart_gradient(ctx, g), csi_lk_chart_hessian(ctx, h);
    return st;
}

static cs_sparse *model_pattern(void *ctx, cs_error *err) { return cs_linkage_hessian_pattern(ctx, err); }

/* The accepted point in q (x, modified in place, is then the new charts' origin). */
static cs_status model_accept(void *ctx, double *x, cs_error *err)
{
    if (csi_lk_chart_scratch(ctx, 0)) csi_lk_chart_to_plain(ctx, x, x);
    return cs_linkage_set_state(ctx, x, err);
}

/* The retraction in q: x is the accepted point (its own plain point), xt goes through scratch 1. */
static cs_status model_retract(void *ctx, const double *x, double *xt, cs_error *err)
{
    double *qt = csi_lk_chart_scratch(ctx, 1);
    if (!qt) return csi_lk_retract_apply(ctx, x, xt, err);
    csi_lk_chart_to_plain(ctx, xt, qt);
    cs_status st = csi_lk_retract_apply(ctx, x, qt, err);
    if (st == CS_OK) csi_lk_chart_from_plain(ctx, qt, xt);
    return st;
}

cs_model cs_linkage_model(cs_linkage *lk)
{
    return (cs_model){.ctx = lk,
                      .nvars = lk->nvars,
                      .energy = model_energy,
                      .gradient = model_gradient,
                      .hessian = model_hessian,
                      .gradient_hessian = model_gradient_hessian,
                      .hessian_pattern = model_pattern,
                      .accept = model_accept,
                      .retract = model_retract,
                      .shift_scale = NULL};
}
