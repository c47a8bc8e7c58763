/* Straight rest state of X-shell linkages and the rest-length solve (see include/cshell/linkage.h).
 *
 * Straight rest (Panetta et al. 2019, "X-Shells", §5): each segment rod is straight and untwisted at
 * rest; its N rest lengths are a fixed linear function of the segment lengths L: a joint edge takes
 * L_c / (N − 1 + ½ f_c) of its controlling segment c (the shorter of a rod's two segments at the
 * joint, f_c the free ends of c), the other edges share L_s − ½ Σ(its joint edges) evenly.
 *
 * Rest-length solve: the assembled flat state of straight strips kinked at the joints is pre-stressed;
 * choose L to minimize the energy of the assembled state with every joint position and free rod end
 * held where the layout puts them (as the reference implementation does before deploying):
 *   f(L) = min_q E(q, p(L))   (q* the held equilibrium).
 * The reduced problem is solved by Newton's method on L with the exact reduced derivatives
 *   ∇f = Mᵀ ∂E/∂l̄,   ∇²f = Mᵀ (∂²E/∂l̄²) M − Cᵀ H⁻¹ C,   C = (∂²E/∂q∂p) ∂p/∂L,
 * H the reduced Hessian of the held equilibrium (its last factorization), one column per segment
 * (a mixed JVP, a back-solve, a mixed VJP), and an Armijo line search on f, each trial warm-started by
 * the first-order sensitivity δq = −H⁻¹ C δL. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "linkage/linkage_internal.h"

extern void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
extern void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a, const int *lda, double *b,
                    const int *ldb, int *info);

/* ---------------------------------------------------------------------------------- */
/* The linear map from segment lengths to rest lengths */

static double joint_edge_share(const cs_linkage *lk, int64_t c)
{
    int f = (lk->segs[c].joint[0] < 0) + (lk->segs[c].joint[1] < 0);
    return 1.0 / ((double)lk->N - 1.0 + 0.5 * f);
}

/* Controlling segment of end k of segment s (a joint end). */
static int64_t end_controller(const cs_linkage *lk, int64_t s, int k)
{
    const csi_lk_segment *sg = &lk->segs[s];
    return lk->rest_ctrl[2 * sg->joint[k] + sg->end[k].slot];
}

void csi_lk_straight_lengths(const cs_linkage *lk, const double *L, int64_t s, double *lbar)
{
    const csi_lk_segment *sg = &lk->segs[s];
    int64_t N = lk->N, nfree = N;
    double rest = L[s];
    for (int k = 0; k < 2; ++k) {
        if (sg->joint[k] < 0) continue;
        int64_t c = end_controller(lk, s, k);
        double l = joint_edge_share(lk, c) * L[c];
        lbar[k == 0 ? 0 : N - 1] = l;
        rest -= 0.5 * l, --nfree;
    }
    for (int64_t e = sg->joint[0] >= 0; e < (sg->joint[1] >= 0 ? N - 1 : N); ++e) lbar[e] = rest / (double)nfree;
}

void csi_lk_straight_lengths_vjp(const cs_linkage *lk, const double *gl, double *gL)
{
    int64_t N = lk->N;
    for (int64_t s = 0; s < lk->ns; ++s, gl += N) {
        const csi_lk_segment *sg = &lk->segs[s];
        int64_t nfree = N - (sg->joint[0] >= 0) - (sg->joint[1] >= 0);
        double gfree = 0;
        for (int64_t e = sg->joint[0] >= 0; e < (sg->joint[1] >= 0 ? N - 1 : N); ++e) gfree += gl[e];
        gfree /= (double)nfree;
        gL[s] += gfree;
        for (int k = 0; k < 2; ++k) {
            if (sg->joint[k] < 0) continue;
            int64_t c = end_controller(lk, s, k);
            gL[c] += joint_edge_share(lk, c) * (gl[k == 0 ? 0 : N - 1] - 0.5 * gfree);
        }
    }
}

cs_status csi_lk_set_straight_rest(cs_linkage *lk, const double *L, cs_error *err)
{
    int64_t N = lk->N, cap = 0;
    for (int64_t s = 0; s < lk->ns; ++s) cap = cs_rod_nparams(lk->segs[s].rod) > cap ? cs_rod_nparams(lk->segs[s].rod) : cap;
    double *p = cs_malloc(sizeof(double) * (size_t)cap);
    if (!p) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = CS_OK;
    for (int64_t s = 0; s < lk->ns && st == CS_OK; ++s) {
        const cs_rod *rod = lk->segs[s].rod;
        cs_rod_params_get(rod, p);
        csi_lk_straight_lengths(lk, L, s, p);
        for (int64_t e = 0; e < N; ++e)
            if (!(p[e] > 0 && isfinite(p[e])))
                st = cs_error_set(err, CS_ERR_INVALID,
                                  "segment %lld: rest length %g of edge %lld is not positive (segment length %g)",
                                  (long long)s, p[e], (long long)e, L[s]);
        /* Straight and untwisted: no rest curvature (2 per interior vertex) nor twist (one each). */
        memset(p + N, 0, sizeof(double) * 3 * (size_t)(N - 1));
    }
    /* All segments checked before any is changed. */
    for (int64_t s = 0; s < lk->ns && st == CS_OK; ++s) {
        cs_rod *rod = lk->segs[s].rod;
        cs_rod_params_get(rod, p);
        csi_lk_straight_lengths(lk, L, s, p);
        memset(p + N, 0, sizeof(double) * 3 * (size_t)(N - 1));
        st = cs_rod_params_set(rod, p, err);
    }
    if (st == CS_OK && L != lk->seg_len) memcpy(lk->seg_len, L, sizeof(double) * (size_t)lk->ns);
    lk->finite_known = false;
    cs_free(p);
    return st;
}

cs_linkage_rest cs_linkage_rest_state(const cs_linkage *lk) { return lk->rest; }

cs_status cs_linkage_segment_rest_lengths(const cs_linkage *lk, double *L, cs_error *err)
{
    if (!lk || !L) return cs_error_set(err, CS_ERR_INVALID, "segment rest lengths: NULL argument");
    if (lk->rest != CS_LINKAGE_REST_STRAIGHT)
        return cs_error_set(err, CS_ERR_INVALID, "segment rest lengths need the straight rest state");
    memcpy(L, lk->seg_len, sizeof(double) * (size_t)lk->ns);
    return CS_OK;
}

cs_status cs_linkage_set_segment_rest_lengths(cs_linkage *lk, const double *L, cs_error *err)
{
    if (!lk || !L) return cs_error_set(err, CS_ERR_INVALID, "segment rest lengths: NULL argument");
    if (lk->rest != CS_LINKAGE_REST_STRAIGHT)
        return cs_error_set(err, CS_ERR_INVALID, "segment rest lengths need the straight rest state");
    for (int64_t s = 0; s < lk->ns; ++s)
        if (!(isfinite(L[s]) && L[s] > 0))
            return cs_error_set(err, CS_ERR_INVALID, "segment %lld: rest length must be finite and > 0", (long long)s);
    return csi_lk_set_straight_rest(lk, L, err);
}

/* ---------------------------------------------------------------------------------- */
/* Reduced derivatives of f(L) = E(q*(L), p(L)) */

cs_rest_length_def cs_rest_length_def_default(void)
{
    cs_rest_length_def d;
    d.max_iterations = 30;
    d.gtol_rel = 1e-9;
    d.gtol_abs = 1e-14;
    d.energy_tol = 1e-14;
    d.newton = cs_newton_def_default();
    d.newton.max_iter = 200;
    d.verbose = false;
    return d;
}

/* Workspace of one solve. */
typedef struct rl_work {
    cs_linkage *lk;
    cs_newton *newton;
    bool *fixed;
    int64_t n, np, ns, N;
    double *q, *gp, *dp, *c, *y, *gl, *H, *gL, *dL, *L, *Lt, *snap;
    int64_t *cptr, *cidx, cnz, ccap; /* C's columns, sparse (reduced_hessian): ns + 1 starts, entries */
    int64_t *poff;                   /* ns: each segment's first parameter */
    double *cval;
    int newton_iterations;
} rl_work;

/* gL = Mᵀ ∂E/∂l̄ at q, with scratch gp (nparams) and gl (N nsegments). */
static cs_status length_gradient(cs_linkage *lk, const double *q, double *gp, double *gl, double *gL, cs_error *err)
{
    cs_status st = cs_linkage_param_gradient(lk, q, gp, err);
    if (st != CS_OK) return st;
    for (int64_t s = 0, off = 0; s < lk->ns; off += cs_rod_nparams(lk->segs[s].rod), ++s)
        memcpy(gl + lk->N * s, gp + off, sizeof(double) * (size_t)lk->N);
    memset(gL, 0, sizeof(double) * (size_t)lk->ns);
    csi_lk_straight_lengths_vjp(lk, gl, gL);
    return CS_OK;
}

cs_status cs_linkage_segment_length_gradient(cs_linkage *lk, const double *q, double *gL, cs_error *err)
{
    if (!lk || !q || !gL) return cs_error_set(err, CS_ERR_INVALID, "segment length gradient: NULL argument");
    if (lk->rest != CS_LINKAGE_REST_STRAIGHT)
        return cs_error_set(err, CS_ERR_INVALID, "segment length gradient needs the straight rest state");
    double *gp = cs_malloc(sizeof(double) * (size_t)(cs_linkage_nparams(lk) + lk->N * lk->ns));
    if (!gp) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = length_gradient(lk, q, gp, gp + cs_linkage_nparams(lk), gL, err);
    cs_free(gp);
    return st;
}

/* ∇f = Mᵀ ∂E/∂l̄ at the held equilibrium q (envelope theorem: ∂E/∂q = 0 on the free variables). */
static cs_status reduced_gradient(rl_work *w, cs_error *err)
{
    return length_gradient(w->lk, w->q, w->gp, w->gl, w->gL, err);
}

/* Parameter change dp for a change dL of the segment lengths (rest lengths only). */
static void params_of_lengths(rl_work *w, const double *dL)
{
    memset(w->dp, 0, sizeof(double) * (size_t)w->np);
    for (int64_t s = 0; s < w->ns; ++s) csi_lk_straight_lengths(w->lk, dL, s, w->dp + w->poff[s]);
}

/* y = H⁻¹ C dL on the free variables (C dL = mixed JVP of dp(dL)). */
static cs_status sensitivity(rl_work *w, const double *dL, cs_error *err)
{
    params_of_lengths(w, dL);
    cs_status st = cs_linkage_mixed_jvp(w->lk, w->q, w->dp, w->c, err);
    for (int64_t i = 0; i < w->n && st == CS_OK; ++i)
        if (w->fixed[i]) w->c[i] = 0;
    if (st == CS_OK) st = cs_newton_solve_last(w->newton, w->c, w->y, err);
    return st;
}

/* Whether n entries of v are all zero. */
static bool all_zero(const double *v, int64_t n)
{
    for (int64_t i = 0; i < n; ++i)
        if (v[i] != 0) return false;
    return true;
}

/* Append the nonzero entries of w->c to the sparse columns of C (w->cidx, w->cval). */
static cs_status keep_column(rl_work *w, cs_error *err)
{
    for (int64_t i = 0; i < w->n; ++i) {
        if (w->c[i] == 0) continue;
        if (w->cnz == w->ccap) {
            int64_t cap = w->ccap ? 2 * w->ccap : 4 * w->n;
            int64_t *idx = cs_realloc(w->cidx, sizeof(int64_t) * (size_t)cap);
            if (idx) w->cidx = idx;
            double *val = idx ? cs_realloc(w->cval, sizeof(double) * (size_t)cap) : NULL;
            if (!val) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
            w->cval = val, w->ccap = cap;
        }
        w->cidx[w->cnz] = i, w->cval[w->cnz++] = w->c[i];
    }
    return CS_OK;
}

/* The direct term Mᵀ (∂²E/∂l̄²) M e_s of column s of ∇²f into col, segment by segment (w->dp holds
 * M e_s: only the segments whose rest lengths it moves contribute). */
static cs_status direct_column(rl_work *w, double *col, cs_error *err)
{
    memset(w->gl, 0, sizeof(double) * (size_t)(w->N * w->ns));
    for (int64_t k = 0; k < w->ns; ++k) {
        const cs_rod *rod = cs_linkage_segment_rod(w->lk, k);
        const double *dl = w->dp + w->poff[k];
        if (!all_zero(dl, w->N) &&
            !cs_rod_rest_length_hvp(rod, cs_linkage_segment_state(w->lk, k), dl, w->gl + w->N * k))
            return cs_error_set(err, CS_ERR_NUMERIC, "segment %lld: degenerate geometry", (long long)k);
    }
    memset(col, 0, sizeof(double) * (size_t)w->ns);
    csi_lk_straight_lengths_vjp(w->lk, w->gl, col);
    return CS_OK;
}

/* w->H ← ∇²f = Mᵀ (∂²E/∂l̄²) M − Cᵀ H⁻¹ C at the held equilibrium w->q. Per segment s, from one
 * placement: the direct term's column and c_s = C e_s on the free variables, kept sparse (a segment's
 * length sets the rest lengths of itself and of the joint edges it controls, so c_s involves a few
 * rods); then the second term's entries c_t · y, y = H⁻¹ c_s (the mixed VJP of y, Cᵀ y, is this
 * product). */
static cs_status reduced_hessian(rl_work *w, cs_error *err)
{
    cs_status st = csi_lk_place_all(w->lk, w->q, err);
    w->cnz = 0;
    for (int64_t s = 0; s < w->ns && st == CS_OK; ++s) {
        w->cptr[s] = w->cnz;
        memset(w->dL, 0, sizeof(double) * (size_t)w->ns);
        w->dL[s] = 1;
        params_of_lengths(w, w->dL);
        csi_lk_mixed_jvp_placed(w->lk, w->dp, w->c);
        for (int64_t i = 0; i < w->n; ++i)
            if (w->fixed[i]) w->c[i] = 0;
        st = keep_column(w, err);
        if (st == CS_OK) st = direct_column(w, w->H + w->ns * s, err);
    }
    w->cptr[w->ns] = w->cnz;
    for (int64_t s = 0; s < w->ns && st == CS_OK; ++s) {
        memset(w->c, 0, sizeof(double) * (size_t)w->n);
        for (int64_t k = w->cptr[s]; k < w->cptr[s + 1]; ++k) w->c[w->cidx[k]] = w->cval[k];
        st = cs_newton_solve_last(w->newton, w->c, w->y, err);
        double *col = w->H + w->ns * s;
        for (int64_t t = 0; t < w->ns && st == CS_OK; ++t) {
            double cy = 0;
            for (int64_t k = w->cptr[t]; k < w->cptr[t + 1]; ++k) cy += w->cval[k] * w->y[w->cidx[k]];
            col[t] -= cy;
        }
    }
    return st;
}

/* Newton step dL = −(∇²f + τ D)⁻¹ ∇f, with the smallest shift τ (relative to the diagonal D) that
 * makes the factorization succeed. */
static cs_status newton_step(rl_work *w, cs_error *err)
{
    int64_t ns = w->ns;
    cs_status st = reduced_hessian(w, err);
    if (st != CS_OK) return st;
    int n = (int)ns, info = 1, one = 1;
    double dmean = 0;
    for (int64_t s = 0; s < ns; ++s) dmean += fabs(w->H[ns * s + s]) / (double)ns;
    double *F = w->H + ns * ns;
    for (double tau = 0; info != 0; tau = tau == 0 ? 1e-10 : 10 * tau) {
        if (tau > 1e6) return cs_error_set(err, CS_ERR_NUMERIC, "rest-length solve: reduced Hessian cannot be factored");
        for (int64_t a = 0; a < ns * ns; ++a) F[a] = 0.5 * (w->H[a] + w->H[(a % ns) * ns + a / ns]);
        for (int64_t s = 0; s < ns; ++s) F[ns * s + s] += tau * dmean;
        dpotrf_("L", &n, F, &n, &info);
    }
    for (int64_t s = 0; s < ns; ++s) w->dL[s] = -w->gL[s];
    dpotrs_("L", &n, &one, F, &n, w->dL, &n, &info);
    return info == 0 ? CS_OK : cs_error_set(err, CS_ERR_NUMERIC, "rest-length solve: step solve failed");
}

/* ---------------------------------------------------------------------------------- */
/* The solve */

static double norm(const double *v, int64_t n)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += v[i] * v[i];
    return sqrt(s);
}

/* Held equilibrium from the current q (the linkage's state on success). */
static cs_status equilibrium(rl_work *w, double *energy, cs_error *err)
{
    cs_newton_report rep;
    cs_status st = cs_newton_solve(w->newton, w->q, &rep, err);
    w->newton_iterations += rep.iterations;
    *energy = rep.energy;
    if (st == CS_OK && rep.status != CS_OK)
        st = cs_error_set(err, rep.status, "rest-length solve: held equilibrium %s after %d iterations",
                          cs_status_name(rep.status), rep.iterations);
    return st;
}

/* Fixed mask of the held problem: the linkage's own, every joint position and every free rod end. */
static bool *held_mask(const cs_linkage *lk)
{
    bool *m = cs_malloc(sizeof(bool) * (size_t)lk->nvars);
    if (!m) return NULL;
    memcpy(m, lk->fixed, sizeof(bool) * (size_t)lk->nvars);
    for (int64_t j = 0; j < lk->nj; ++j)
        for (int c = 0; c < 3; ++c) m[CS_JV_N * j + CS_JV_P + c] = true;
    for (int64_t s = 0; s < lk->ns; ++s) {
        const csi_lk_segment *sg = &lk->segs[s];
        for (int k = 0; k < 2; ++k) {
            if (sg->joint[k] >= 0) continue;
            int64_t v = k == 0 ? 0 : lk->N;
            for (int c = 0; c < 3; ++c) m[sg->map[3 * v + c]] = true;
        }
    }
    return m;
}

/* One Armijo line search along dL; on success w->L and the linkage hold the new point. */
static cs_status line_search(rl_work *w, double *f, cs_error *err)
{
    double slope = 0;
    for (int64_t s = 0; s < w->ns; ++s) slope += w->gL[s] * w->dL[s];
    if (!(slope < 0)) return cs_error_set(err, CS_STALLED, "rest-length solve: no descent direction");
    cs_status st = sensitivity(w, w->dL, err); /* y = H⁻¹ C dL: the first-order state change is −α y */
    if (st != CS_OK) return st;
    double *y0 = w->c;
    memcpy(y0, w->y, sizeof(double) * (size_t)w->n);
    csi_lk_snapshot_save(w->lk, w->snap);
    for (double alpha = 1; alpha > 1e-8; alpha *= 0.5) {
        for (int64_t s = 0; s < w->ns; ++s) w->Lt[s] = w->L[s] + alpha * w->dL[s];
        cs_error e2;
        double ft = INFINITY;
        /* a trial point that is not valid is a failed trial, but out of memory is an error */
        cs_status ts = csi_lk_set_straight_rest(w->lk, w->Lt, &e2);
        if (ts == CS_OK) {
            for (int64_t i = 0; i < w->n; ++i) w->q[i] -= alpha * y0[i];
            if ((ts = equilibrium(w, &ft, &e2)) != CS_OK) ft = INFINITY;
        }
        if (ft <= *f + 1e-4 * alpha * slope) {
            memcpy(w->L, w->Lt, sizeof(double) * (size_t)w->ns);
            *f = ft;
            return CS_OK;
        }
        csi_lk_snapshot_restore(w->lk, w->snap, w->q);
        if (ts == CS_ERR_NOMEM) {
            csi_lk_set_straight_rest(w->lk, w->L, NULL);
            return cs_error_set(err, ts, "%s", e2.message);
        }
        if ((st = csi_lk_set_straight_rest(w->lk, w->L, err)) != CS_OK) return st;
    }
    /* Keep the factorization consistent with the restored state for the caller's next use. */
    double e0;
    equilibrium(w, &e0, NULL);
    return cs_error_set(err, CS_STALLED, "rest-length solve: line search stalled");
}

static cs_status rl_alloc(rl_work *w, cs_linkage *lk, cs_error *err)
{
    w->lk = lk, w->n = lk->nvars, w->np = cs_linkage_nparams(lk), w->ns = lk->ns, w->N = lk->N;
    size_t n = (size_t)w->n, np = (size_t)w->np, ns = (size_t)w->ns;
    w->q = cs_malloc(sizeof(double) * (3 * n + 2 * np + (size_t)w->N * ns + 2 * ns * ns + 4 * ns));
    w->snap = cs_malloc(sizeof(double) * (size_t)csi_lk_snapshot_size(lk));
    w->cptr = cs_malloc(sizeof(int64_t) * (2 * ns + 1));
    if (!w->q || !w->snap || !w->cptr) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    w->poff = w->cptr + ns + 1;
    for (int64_t s = 0, off = 0; s < w->ns; off += cs_rod_nparams(lk->segs[s].rod), ++s) w->poff[s] = off;
    w->c = w->q + n, w->y = w->c + n, w->gp = w->y + n, w->dp = w->gp + np;
    w->gl = w->dp + np, w->H = w->gl + (size_t)w->N * ns, w->gL = w->H + 2 * ns * ns, w->dL = w->gL + ns;
    w->L = w->dL + ns, w->Lt = w->L + ns;
    memcpy(w->q, lk->q, sizeof(double) * n);
    memcpy(w->L, lk->seg_len, sizeof(double) * ns);
    return CS_OK;
}

/* The work of a solve on lk: buffers, the held mask and its solver, and the held equilibrium from
 * the linkage's state (energy *f). */
static cs_status rl_open(rl_work *w, cs_linkage *lk, const cs_newton_def *nd, double *f, cs_error *err)
{
    memset(w, 0, sizeof *w);
    bool *mask = held_mask(lk);
    cs_status st = mask ? rl_alloc(w, lk, err) : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    w->fixed = mask;
    cs_model model = cs_linkage_model(lk);
    if (st == CS_OK && !(w->newton = cs_newton_create(&model, mask, nd, err))) st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK) st = equilibrium(w, f, err);
    return st;
}

static void rl_close(rl_work *w)
{
    cs_newton_destroy(&w->newton);
    cs_free(w->fixed), cs_free(w->q), cs_free(w->snap), cs_free(w->cptr), cs_free(w->cidx), cs_free(w->cval);
}

cs_status cs_linkage_rest_length_solve(cs_linkage *lk, const cs_rest_length_def *def, cs_rest_length_report *rep,
                                       cs_error *err)
{
    cs_rest_length_def d = def ? *def : cs_rest_length_def_default();
    cs_rest_length_report r;
    memset(&r, 0, sizeof r);
    if (!lk) return cs_error_set(err, CS_ERR_INVALID, "rest-length solve: NULL linkage");
    if (lk->rest != CS_LINKAGE_REST_STRAIGHT)
        return cs_error_set(err, CS_ERR_INVALID, "rest-length solve needs the straight rest state");
    if (d.max_iterations < 0 || !(d.gtol_rel >= 0) || !(d.gtol_abs >= 0) || !(d.energy_tol >= 0))
        return cs_error_set(err, CS_ERR_INVALID, "rest-length solve: invalid options");
    double t0 = cs_clock_seconds();
    rl_work w;
    double f = 0;
    cs_status st = rl_open(&w, lk, &d.newton, &f, err);
    r.energy0 = f;
    if (st == CS_OK) st = reduced_gradient(&w, err);
    if (st == CS_OK) r.grad_norm0 = norm(w.gL, w.ns);
    while (st == CS_OK) {
        r.grad_norm = norm(w.gL, w.ns);
        if (d.verbose)
            fprintf(stderr, "rest lengths: iteration %d, energy %.10g J, |df/dL| %.3e\n", r.iterations, f, r.grad_norm);
        if (r.grad_norm <= d.gtol_rel * r.grad_norm0 || r.grad_norm <= d.gtol_abs) break;
        if (r.iterations >= d.max_iterations) {
            st = CS_NOT_CONVERGED;
            cs_error_set(err, st, "rest-length solve: |df/dL| %.3e after %d iterations", r.grad_norm, r.iterations);
            break;
        }
        ++r.iterations;
        if ((st = newton_step(&w, err)) != CS_OK) break;
        /* Converged to round-off when the step's predicted decrease is below the energy's precision. */
        double pred = 0;
        for (int64_t s = 0; s < w.ns; ++s) pred -= w.gL[s] * w.dL[s];
        if (pred <= d.energy_tol * fabs(f)) break;
        if ((st = line_search(&w, &f, err)) != CS_OK) break;
        st = reduced_gradient(&w, err);
    }
    r.energy = f, r.status = st, r.newton_iterations = w.newton_iterations, r.seconds = cs_clock_seconds() - t0;
    if (rep) *rep = r;
    rl_close(&w);
    return st;
}

cs_status csi_lk_rest_length_hessian(cs_linkage *lk, const cs_newton_def *nd, double *H, cs_error *err)
{
    rl_work w;
    double f = 0;
    cs_status st = rl_open(&w, lk, nd, &f, err);
    if (st == CS_OK) st = reduced_hessian(&w, err);
    if (st == CS_OK) memcpy(H, w.H, sizeof(double) * (size_t)(w.ns * w.ns));
    rl_close(&w);
    return st;
}
