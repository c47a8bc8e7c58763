/* Trust-region Newton–CG with an augmented Lagrangian for the inequality constraints and projection
 * for the bounds (cshell/optimizer.h, CS_OPT_NEWTON_CG), and its resumable state.
 *
 * Inner problem (Nocedal & Wright 2006, Alg. 4.1 with Steihaug–Toint CG, Alg. 7.2): minimize the
 * augmented Lagrangian (Powell–Hestenes–Rockafellar for c_i ≥ 0, N&W eq. 17.65; Birgin & Martínez
 * 2014, "Practical Augmented Lagrangian Methods", ch. 4)
 *   Φ(z) = f(z) + Σ_i ψ(c_i), ψ(t) = −λ t + μ t²/2 when λ − μ t > 0, else −λ²/(2μ),
 *   ∇Φ = ∇f − Σ_i w_i ∇c_i,  w_i = max(λ_i − μ c_i, 0)
 * over the box. The model Hessian is B = H + μ Σ_{w_i>0} ∇c_i ∇c_iᵀ with H either the problem's
 * Hessian-vector product of f plus a limited-memory SR1 matrix of the constraints' curvature
 * −Σ w_i ∇²c_i (from the secant pairs of −Σ w_i ∇c_i: the constraints give no Hessians, and leaving
 * the term out makes the Newton step too long by the factor 1 + λ‖∇²c‖/‖∇²f‖, so that the trust
 * region rejects it), or, without an HVP, an L-BFGS matrix of the Lagrangian ∇f − Σ w_i ∇c_i. The augmented Lagrangian rather than a log-barrier: it starts from infeasible
 * points, never needs a strictly feasible trial point (a barrier's trial steps must stay inside, which
 * mixes with failed evaluations), and keeps the subproblems' conditioning bounded (μ stays moderate
 * once λ converges), which matters on already ill-conditioned designs.
 *
 * Bounds: the variables at a bound whose gradient points out are fixed for the step (the others are
 * free); the CG step s on the free ones is projected, d = P(z + s) − z, and its model decrease
 * recomputed; when that is not a decrease, the step is cut back to the box along s instead.
 *
 * Outer loop: once the projected gradient of Φ is below ω, λ ← w, and μ ← 10 μ when the complementarity
 * measure V = max_i |min(c_i, λ_i/μ)| fell by less than half (Birgin & Martínez, Alg. 4.1); ω ← ω/10
 * down to gtol.
 *
 * A trial point that cannot be evaluated is a rejected step: the radius shrinks to a quarter of the
 * step. The whole state lives in cs_opt_state, so that a run resumes bitwise. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "optimize/opt_internal.h"

#define MU_MAX 1e12
#define LAMBDA_MAX 1e20

struct cs_opt_state {
    int64_t n;
    int m;
    /* parameters fixed at creation */
    int mem, cg_max, max_failures;
    double radius0, radius_max, penalty0;
    /* progress */
    int64_t phase; /* 0: start point not evaluated yet, 1: running */
    int64_t iter, outer;
    double delta, mu, omega, vprev, f, last_step;
    double gnorm0;                 /* ‖projected ∇Φ‖ at the start: scale of the CG forcing term */
    double *z, *g, *c, *jac, *lam; /* n, n, m, m × n, m */
    int64_t hvp_mode;              /* 1: the problem's HVP (+ SR1 of the constraint curvature), 0: L-BFGS */
    int64_t npairs, head;          /* secant pairs: ring of mem, head = next slot */
    double *S, *Y;                 /* mem × n */
    csi_opt_track track;
    /* scratch (not part of the saved state) */
    double *G, *w, *r, *p, *Bp, *s, *Bs, *d, *Bd, *zt, *gt, *ct, *jact, *y, *av, *bv;
    unsigned char *fixed;
    double sigma, *gam;
    int64_t nunrolled; /* terms in av / bv / gam (unrolled BFGS, or SR1 terms) */
};

static double dot(int64_t n, const double *a, const double *b)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += a[i] * b[i];
    return s;
}

static double clampb(const cs_opt_problem *p, int64_t i, double v)
{
    if (p->lower && v < p->lower[i]) v = p->lower[i];
    if (p->upper && v > p->upper[i]) v = p->upper[i];
    return v;
}

/* ---- state ------------------------------------------------------------------------------------ */

static cs_status state_alloc(cs_opt_state *s, int fwin, cs_error *err)
{
    size_t n = (size_t)s->n, m = (size_t)s->m, mem = (size_t)s->mem, m1 = m ? m : 1;
    cs_status st = csi_opt_track_init(&s->track, s->n, s->m, fwin, err);
    if (st != CS_OK) return st;
    double **vn[] = {&s->z, &s->g, &s->G, &s->r, &s->p, &s->Bp, &s->s, &s->Bs, &s->d, &s->Bd, &s->zt, &s->gt, &s->y};
    for (size_t i = 0; i < sizeof vn / sizeof vn[0]; ++i) *vn[i] = cs_calloc(n, sizeof(double));
    double **vm[] = {&s->c, &s->lam, &s->w, &s->ct};
    for (size_t i = 0; i < sizeof vm / sizeof vm[0]; ++i) *vm[i] = cs_calloc(m1, sizeof(double));
    s->jac = cs_calloc(m1 * n, sizeof(double));
    s->jact = cs_calloc(m1 * n, sizeof(double));
    s->S = cs_calloc(mem * n, sizeof(double));
    s->Y = cs_calloc(mem * n, sizeof(double));
    s->av = cs_calloc(mem * n, sizeof(double));
    s->bv = cs_calloc(mem * n, sizeof(double));
    s->fixed = cs_calloc(n, 1);
    s->gam = cs_calloc(mem, sizeof(double));
    bool ok = s->jac && s->jact && s->S && s->Y && s->av && s->bv && s->fixed && s->gam;
    for (size_t i = 0; i < sizeof vn / sizeof vn[0]; ++i) ok = ok && *vn[i];
    for (size_t i = 0; i < sizeof vm / sizeof vm[0]; ++i) ok = ok && *vm[i];
    if (!ok) return cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory for the Newton-CG state (n = %lld)", (long long)s->n);
    return CS_OK;
}

void cs_opt_state_destroy(cs_opt_state **sp)
{
    if (!sp || !*sp) return;
    cs_opt_state *s = *sp;
    csi_opt_track_free(&s->track);
    double *a[] = {s->z, s->g, s->G, s->r, s->p, s->Bp, s->s, s->Bs, s->d, s->Bd, s->zt, s->gt, s->y,
                   s->c, s->lam, s->w, s->ct, s->jac, s->jact, s->S, s->Y, s->av, s->bv};
    for (size_t i = 0; i < sizeof a / sizeof a[0]; ++i) cs_free(a[i]);
    cs_free(s->fixed);
    cs_free(s->gam);
    cs_free(s);
    *sp = NULL;
}

cs_status cs_opt_state_create(const cs_opt_problem *p, const cs_opt_def *def, const double *z0,
                              cs_opt_state **out, cs_error *err)
{
    CS_ASSERT(out);
    *out = NULL;
    cs_status st = csi_opt_check(p, def, err);
    if (st != CS_OK) return st;
    if (!z0 || !cs_all_finite(z0, (size_t)p->n)) return cs_error_set(err, CS_ERR_INVALID, "optimizer: the start point is NULL or not finite");
    cs_opt_state *s = cs_calloc(1, sizeof *s);
    if (!s) return cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory");
    s->n = p->n;
    s->m = p->m;
    s->mem = def->lbfgs_memory;
    s->cg_max = def->cg_max_iterations ? def->cg_max_iterations : (int)(p->n < 500 ? p->n : 500);
    s->max_failures = def->max_failures;
    s->radius0 = def->radius0;
    s->radius_max = def->radius_max;
    s->penalty0 = def->penalty0;
    s->hvp_mode = p->hvp != NULL;
    st = state_alloc(s, def->ftol_window, err);
    if (st != CS_OK) {
        cs_opt_state_destroy(&s);
        return st;
    }
    memcpy(s->z, z0, (size_t)p->n * sizeof(double));
    s->delta = s->radius0;
    s->mu = s->penalty0;
    *out = s;
    return CS_OK;
}

const double *cs_opt_state_z(const cs_opt_state *s)
{
    CS_ASSERT(s);
    return s->z;
}

int64_t cs_opt_state_iterations(const cs_opt_state *s)
{
    CS_ASSERT(s);
    return s->iter;
}

/* ---- L-BFGS: B v = σ v + Σ_j (b_jᵀv) b_j − (a_jᵀv) a_j (N&W eq. 7.24 unrolled) --------------------
 * The trust-region CG needs products with the Hessian approximation B itself, not with its inverse
 * that the two-loop recursion applies; the unrolled form gives B v from the same m pairs in O(m n)
 * (the vectors a_j, b_j are rebuilt in O(m² n) when a pair is added, and after a load). */

/* HVP mode: the constraint curvature C ≈ −Σ w_i ∇²c_i as limited-memory SR1 (N&W eq. 6.24) from
 * the pairs (s_j, r_j = −Σ w_i Δ∇c_i), oldest first: C = Σ_k γ_k u_k u_kᵀ, u = r_j − C s_j,
 * γ = 1/(uᵀs_j), a pair skipped when |uᵀs_j| < 1e-8 ‖u‖‖s_j‖ (N&W eq. 6.26). SR1 rather than BFGS:
 * the constraint part of the Lagrangian's Hessian is often indefinite (a nonconvex feasible set). */
static void sr1_rebuild(cs_opt_state *s)
{
    int64_t n = s->n, k = s->npairs, mem = s->mem;
    for (int64_t j = 0; j < k; ++j) {
        int64_t slot = (s->head - k + j + 2 * mem) % mem;
        const double *sj = s->S + slot * n, *rj = s->Y + slot * n;
        double *u = s->av + s->nunrolled * n;
        memcpy(u, rj, (size_t)n * sizeof(double));
        for (int64_t l = 0; l < s->nunrolled; ++l) {
            const double *ul = s->av + l * n;
            double cf = s->gam[l] * dot(n, ul, sj);
            for (int64_t i = 0; i < n; ++i) u[i] -= cf * ul[i];
        }
        double us = dot(n, u, sj), uu = dot(n, u, u), ss = dot(n, sj, sj);
        if (!(fabs(us) >= 1e-8 * sqrt(uu * ss)) || uu == 0) continue;
        s->gam[s->nunrolled++] = 1 / us;
    }
}

/* Rebuild the quasi-Newton terms from the pairs: SR1 (HVP mode) or BFGS, for which
 * a_j = B_j s_j / √(s_jᵀB_j s_j) and b_j = y_j / √(y_jᵀs_j), oldest pair first. */
static void lbfgs_unroll(cs_opt_state *s)
{
    int64_t n = s->n, k = s->npairs, mem = s->mem;
    s->nunrolled = 0;
    s->sigma = 1;
    if (s->hvp_mode) {
        sr1_rebuild(s);
        return;
    }
    if (!k) return;
    int64_t newest = (s->head - 1 + mem) % mem;
    const double *sn = s->S + newest * n, *yn = s->Y + newest * n;
    s->sigma = dot(n, yn, yn) / dot(n, sn, yn); /* B0 = σ I, N&W eq. 7.20 inverted */
    for (int64_t j = 0; j < k; ++j) {
        int64_t slot = (s->head - k + j + 2 * mem) % mem;
        const double *sj = s->S + slot * n, *yj = s->Y + slot * n;
        double *a = s->av + s->nunrolled * n, *b = s->bv + s->nunrolled * n;
        for (int64_t i = 0; i < n; ++i) a[i] = s->sigma * sj[i];
        for (int64_t l = 0; l < s->nunrolled; ++l) {
            const double *al = s->av + l * n, *bl = s->bv + l * n;
            double cb = dot(n, bl, sj), ca = dot(n, al, sj);
            for (int64_t i = 0; i < n; ++i) a[i] += cb * bl[i] - ca * al[i];
        }
        double sbs = dot(n, sj, a), ys = dot(n, yj, sj);
        if (!(sbs > 0) || !(ys > 0)) continue;
        double ia = 1 / sqrt(sbs), ib = 1 / sqrt(ys);
        for (int64_t i = 0; i < n; ++i) {
            a[i] *= ia;
            b[i] = yj[i] * ib;
        }
        ++s->nunrolled;
    }
}

static void lbfgs_product(const cs_opt_state *s, const double *v, double *out)
{
    int64_t n = s->n;
    for (int64_t i = 0; i < n; ++i) out[i] = s->sigma * v[i];
    for (int64_t l = 0; l < s->nunrolled; ++l) {
        const double *a = s->av + l * n, *b = s->bv + l * n;
        double cb = dot(n, b, v), ca = dot(n, a, v);
        for (int64_t i = 0; i < n; ++i) out[i] += cb * b[i] - ca * a[i];
    }
}

/* Keep the pair (sv, yv); for BFGS only when its curvature is clearly positive. */
static void lbfgs_add(cs_opt_state *s, const double *sv, const double *yv)
{
    int64_t n = s->n;
    double sy = dot(n, sv, yv), ss = dot(n, sv, sv), yy = dot(n, yv, yv);
    if (!s->hvp_mode && !(sy > 1e-10 * sqrt(ss * yy))) return;
    memcpy(s->S + s->head * n, sv, (size_t)n * sizeof(double));
    memcpy(s->Y + s->head * n, yv, (size_t)n * sizeof(double));
    s->head = (s->head + 1) % s->mem;
    if (s->npairs < s->mem) ++s->npairs;
    lbfgs_unroll(s);
}

/* ---- the model ------------------------------------------------------------------------------------ */

/* w_i = max(λ_i − μ c_i, 0), G = ∇f − Σ w_i ∇c_i and Φ at the current iterate. */
static double al_gradient(cs_opt_state *s, const double *f_g, const double *c, const double *jac, double f,
                          double *w, double *G)
{
    int64_t n = s->n;
    double phi = f;
    memcpy(G, f_g, (size_t)n * sizeof(double));
    for (int i = 0; i < s->m; ++i) {
        double t = s->lam[i] - s->mu * c[i];
        w[i] = t > 0 ? t : 0;
        phi += t > 0 ? -s->lam[i] * c[i] + 0.5 * s->mu * c[i] * c[i] : -s->lam[i] * s->lam[i] / (2 * s->mu);
        if (w[i] == 0) continue;
        const double *ji = jac + (size_t)i * n;
        for (int64_t j = 0; j < n; ++j) G[j] -= w[i] * ji[j];
    }
    return phi;
}

/* out = B v on the free variables (v zero on the fixed ones). */
static cs_status model_product(cs_opt_state *s, const cs_opt_problem *p, const double *v, double *out,
                               cs_error *err)
{
    int64_t n = s->n;
    if (p->hvp) {
        cs_error e;
        cs_error_clear(&e);
        cs_status st = p->hvp(p->ctx, s->z, v, out, &e);
        if (st == CS_OK && !cs_all_finite(out, (size_t)n)) {
            st = CS_ERR_NUMERIC;
            cs_error_set(&e, st, "the Hessian-vector product is not finite");
        }
        if (st != CS_OK)
            return cs_error_set(err, st < 0 ? st : CS_ERR_NUMERIC, "Hessian-vector product failed: %s",
                                e.message[0] ? e.message : cs_status_name(st));
        for (int64_t l = 0; l < s->nunrolled; ++l) {
            const double *u = s->av + l * n;
            double cf = s->gam[l] * dot(n, u, v);
            for (int64_t j = 0; j < n; ++j) out[j] += cf * u[j];
        }
    } else {
        lbfgs_product(s, v, out);
    }
    for (int i = 0; i < s->m; ++i) {
        if (s->w[i] == 0) continue;
        const double *ji = s->jac + (size_t)i * n;
        double cf = s->mu * dot(n, ji, v);
        for (int64_t j = 0; j < n; ++j) out[j] += cf * ji[j];
    }
    for (int64_t j = 0; j < n; ++j)
        if (s->fixed[j]) out[j] = 0;
    return CS_OK;
}

/* τ > 0 with ‖a + τ b‖ = Δ. */
static double to_boundary(int64_t n, const double *a, const double *b, double delta)
{
    double bb = dot(n, b, b), ab = dot(n, a, b), aa = dot(n, a, a);
    double disc = ab * ab + bb * (delta * delta - aa);
    if (disc < 0) disc = 0;
    return (-ab + sqrt(disc)) / bb;
}

/* Steihaug–Toint CG for min Gᵀs + ½ sᵀBs, ‖s‖ ≤ Δ, on the free variables: s and Bs; *boundary when the
 * step reached the trust region's boundary. */
static cs_status steihaug(cs_opt_state *s, const cs_opt_problem *p, bool *boundary, cs_error *err)
{
    int64_t n = s->n;
    *boundary = false;
    memset(s->s, 0, (size_t)n * sizeof(double));
    memset(s->Bs, 0, (size_t)n * sizeof(double));
    for (int64_t j = 0; j < n; ++j) {
        s->r[j] = s->fixed[j] ? 0 : s->G[j];
        s->p[j] = -s->r[j];
    }
    double rr = dot(n, s->r, s->r), rn0 = sqrt(rr);
    /* forcing sequence (N&W eq. 7.3, relative to the first gradient so that it does not depend on the
     * objective's scale); an L-BFGS model costs O(mem n) per product and is solved to 1e-8 */
    double eta = s->hvp_mode ? fmin(0.5, sqrt(rn0 / fmax(s->gnorm0, 1e-300))) : 1e-8;
    double tol = eta * rn0;
    for (int it = 0; it < s->cg_max && rr > 0; ++it) {
        cs_status st = model_product(s, p, s->p, s->Bp, err);
        if (st != CS_OK) return st;
        double kappa = dot(n, s->p, s->Bp);
        double alpha = kappa > 0 ? rr / kappa : 0;
        bool out = kappa <= 0;
        if (!out) {
            double ss = 0;
            for (int64_t j = 0; j < n; ++j) {
                double v = s->s[j] + alpha * s->p[j];
                ss += v * v;
            }
            out = sqrt(ss) >= s->delta;
        }
        if (out) {
            double tau = to_boundary(n, s->s, s->p, s->delta);
            for (int64_t j = 0; j < n; ++j) {
                s->s[j] += tau * s->p[j];
                s->Bs[j] += tau * s->Bp[j];
            }
            *boundary = true;
            return CS_OK;
        }
        for (int64_t j = 0; j < n; ++j) {
            s->s[j] += alpha * s->p[j];
            s->Bs[j] += alpha * s->Bp[j];
            s->r[j] += alpha * s->Bp[j];
        }
        double rr1 = dot(n, s->r, s->r);
        if (sqrt(rr1) <= tol) break;
        double beta = rr1 / rr;
        for (int64_t j = 0; j < n; ++j) s->p[j] = -s->r[j] + beta * s->p[j];
        rr = rr1;
    }
    return CS_OK;
}

/* ---- the iteration ------------------------------------------------------------------------------- */

/* Variables at a bound whose gradient G points out of the box are fixed for this step. */
static void fix_active(cs_opt_state *s, const cs_opt_problem *p)
{
    for (int64_t j = 0; j < s->n; ++j) {
        bool lo = p->lower && s->z[j] <= p->lower[j] && s->G[j] > 0;
        bool hi = p->upper && s->z[j] >= p->upper[j] && s->G[j] < 0;
        s->fixed[j] = lo || hi;
    }
}

/* Convergence test and augmented-Lagrangian updates at the start of an iteration. Returns false when
 * the run must stop (r->done). *kkt: the KKT residual at the iterate. */
static bool check_and_update(cs_opt_state *s, csi_opt_run *r, double *kkt)
{
    const cs_opt_problem *p = r->p;
    const cs_opt_def *def = r->def;
    for (int round = 0; round < 60; ++round) {
        al_gradient(s, s->g, s->c, s->jac, s->f, s->w, s->G);
        double pi = csi_opt_projected_norm(s->n, s->z, p->lower, p->upper, s->G);
        double viol = csi_opt_max_violation(s->m, s->c), compl = 0;
        for (int i = 0; i < s->m; ++i) compl = fmax(compl, fabs(fmin(s->c[i], s->w[i])));
        *kkt = fmax(pi, compl);
        if (pi <= def->gtol && viol <= def->ctol && compl <= def->ctol) {
            if (s->m == 0)
                return csi_opt_stop(r, CS_OPT_CONVERGED, "projected gradient norm %.3g <= gtol %g", pi, def->gtol);
            return csi_opt_stop(r, CS_OPT_CONVERGED, "KKT: projected Lagrangian gradient %.3g <= gtol %g, violation %.3g and complementarity %.3g <= ctol %g",
                                pi, def->gtol, viol, compl, def->ctol);
        }
        if (s->m == 0 || pi > s->omega) return true;
        /* the subproblem is solved to ω: update the multipliers, maybe the penalty */
        double V = 0;
        for (int i = 0; i < s->m; ++i) V = fmax(V, fabs(fmin(s->c[i], s->lam[i] / s->mu)));
        for (int i = 0; i < s->m; ++i) s->lam[i] = fmin(s->w[i], LAMBDA_MAX);
        if (s->outer > 0 && V > 0.5 * s->vprev) {
            s->mu *= 10;
            s->npairs = s->head = 0; /* the model's curvature changed: start L-BFGS afresh */
            lbfgs_unroll(s);
            if (s->mu > MU_MAX)
                return csi_opt_stop(r, CS_OPT_STALLED, "augmented-Lagrangian penalty above %g: constraint violation %.3g > ctol %g cannot be reduced",
                                    MU_MAX, viol, def->ctol);
        }
        s->vprev = V;
        s->omega = fmax(0.1 * s->omega, def->gtol);
        ++s->outer;
    }
    return csi_opt_stop(r, CS_OPT_STALLED, "augmented-Lagrangian updates do not converge (projected gradient %.3g, violation %.3g)", *kkt, csi_opt_max_violation(s->m, s->c));
}

/* One trust-region iteration from the current iterate. False when the run must stop. */
static bool iterate(cs_opt_state *s, csi_opt_run *r, cs_error *err)
{
    const cs_opt_problem *p = r->p;
    int64_t n = s->n;
    int m = s->m;
    double phi = al_gradient(s, s->g, s->c, s->jac, s->f, s->w, s->G);
    fix_active(s, p);
    bool boundary;
    cs_status st;
    /* a free variable on a bound that the step would push out is fixed too, and the step solved again */
    for (;;) {
        st = steihaug(s, p, &boundary, err);
        if (st != CS_OK) {
            r->error = st;
            return csi_opt_stop(r, CS_OPT_ERROR, "%s", err ? err->message : "Hessian-vector product failed");
        }
        bool more = false;
        for (int64_t j = 0; j < n; ++j) {
            if (s->fixed[j]) continue;
            if ((p->lower && s->z[j] <= p->lower[j] && s->s[j] < 0) || (p->upper && s->z[j] >= p->upper[j] && s->s[j] > 0)) {
                s->fixed[j] = 1;
                more = true;
            }
        }
        if (!more) break;
    }
    /* the projected step, or the step cut back to the box */
    bool same = true;
    for (int64_t j = 0; j < n; ++j) {
        s->zt[j] = clampb(p, j, s->z[j] + s->s[j]);
        s->d[j] = s->zt[j] - s->z[j];
        same = same && s->d[j] == s->s[j];
    }
    double pred;
    if (same) {
        pred = -(dot(n, s->G, s->s) + 0.5 * dot(n, s->s, s->Bs));
    } else {
        st = model_product(s, p, s->d, s->Bd, err);
        if (st != CS_OK) {
            r->error = st;
            return csi_opt_stop(r, CS_OPT_ERROR, "%s", err ? err->message : "Hessian-vector product failed");
        }
        pred = -(dot(n, s->G, s->d) + 0.5 * dot(n, s->d, s->Bd));
        if (!(pred > 0)) {
            double amax = 1;
            for (int64_t j = 0; j < n; ++j) {
                if (s->s[j] < 0 && p->lower && isfinite(p->lower[j])) amax = fmin(amax, (p->lower[j] - s->z[j]) / s->s[j]);
                if (s->s[j] > 0 && p->upper && isfinite(p->upper[j])) amax = fmin(amax, (p->upper[j] - s->z[j]) / s->s[j]);
            }
            amax = fmax(amax, 0);
            for (int64_t j = 0; j < n; ++j) {
                s->zt[j] = clampb(p, j, s->z[j] + amax * s->s[j]);
                s->d[j] = s->zt[j] - s->z[j];
            }
            pred = -(amax * dot(n, s->G, s->s) + 0.5 * amax * amax * dot(n, s->s, s->Bs));
        }
    }
    double dn = sqrt(dot(n, s->d, s->d));
    if (!(pred > 0) || dn == 0)
        return csi_opt_stop(r, CS_OPT_STALLED, "no model decrease along the projected step (projected gradient %.3g)",
                            csi_opt_projected_norm(n, s->z, p->lower, p->upper, s->G));
    double ft;
    st = csi_opt_eval(r, s->zt, &ft, s->gt, s->ct, s->jact);
    if (st < 0) {
        if (err) cs_error_set(err, st, "%s", r->message);
        return false;
    }
    bool accepted = false;
    if (st == CS_OK) {
        /* secant pair with the current multiplier estimates w: of the Lagrangian (L-BFGS), or of
         * its constraint part alone (HVP mode, SR1) */
        if (!s->hvp_mode || m) {
            for (int64_t j = 0; j < n; ++j) s->y[j] = s->hvp_mode ? 0 : s->gt[j] - s->g[j];
            for (int i = 0; i < m; ++i) {
                if (s->w[i] == 0) continue;
                const double *a = s->jact + (size_t)i * n, *b = s->jac + (size_t)i * n;
                for (int64_t j = 0; j < n; ++j) s->y[j] -= s->w[i] * (a[j] - b[j]);
            }
            lbfgs_add(s, s->d, s->y);
        }
        double phit = ft;
        for (int i = 0; i < m; ++i) {
            double t = s->lam[i] - s->mu * s->ct[i];
            phit += t > 0 ? -s->lam[i] * s->ct[i] + 0.5 * s->mu * s->ct[i] * s->ct[i] : -s->lam[i] * s->lam[i] / (2 * s->mu);
        }
        /* round-off guard of the ratio (Conn, Gould & Toint 2000, §17.4.2) */
        double delta_r = 10 * 2.220446049250313e-16 * fmax(1, fabs(phi));
        double rho = (phi - phit + delta_r) / (pred + delta_r);
        if (rho < 0.25) s->delta = 0.25 * dn;
        else if (rho > 0.75 && boundary) s->delta = fmin(2 * s->delta, s->radius_max);
        if (rho >= 1e-4) {
            accepted = true;
            memcpy(s->z, s->zt, (size_t)n * sizeof(double));
            memcpy(s->g, s->gt, (size_t)n * sizeof(double));
            if (m) {
                memcpy(s->c, s->ct, (size_t)m * sizeof(double));
                memcpy(s->jac, s->jact, (size_t)m * (size_t)n * sizeof(double));
            }
            s->f = ft;
        }
    } else {
        s->delta = 0.25 * dn; /* a point that cannot be evaluated: reject and shrink */
    }
    s->last_step = accepted ? dn : 0;
    ++s->iter;
    if (s->track.consecutive >= s->max_failures)
        return csi_opt_stop(r, CS_OPT_FAILED_EVALUATIONS, "%lld consecutive trial points could not be evaluated (max_failures)",
                            (long long)s->track.consecutive);
    double zn = 0;
    for (int64_t j = 0; j < n; ++j) zn = fmax(zn, fabs(s->z[j]));
    if (s->delta < 1e-15 * fmax(1, zn)) {
        if (s->track.consecutive > 0)
            return csi_opt_stop(r, CS_OPT_FAILED_EVALUATIONS, "trust radius %.3g collapsed on trial points that cannot be evaluated", s->delta);
        return csi_opt_stop(r, CS_OPT_STALLED, "trust radius %.3g collapsed (no decrease of the model is realized)", s->delta);
    }
    if (!accepted && r->def->xtol > 0 && s->delta < r->def->xtol * fmax(1, zn) &&
        csi_opt_max_violation(s->m, s->c) <= r->def->ctol)
        return csi_opt_stop(r, CS_OPT_CONVERGED, "trust radius %.3g below xtol %g (relative to the iterate)", s->delta,
                            r->def->xtol);
    return csi_opt_iteration_end(r, s->iter, s->z, s->f, s->c, s->last_step, accepted);
}

cs_status cs_opt_state_run(cs_opt_state *s, const cs_opt_problem *p, const cs_opt_def *def, double *z,
                           cs_opt_report *report, cs_error *err)
{
    CS_ASSERT(s && report && z);
    memset(report, 0, sizeof *report);
    report->status = CS_OPT_ERROR;
    cs_status st = csi_opt_check(p, def, err);
    if (st != CS_OK) return st;
    if (p->n != s->n || p->m != s->m || (p->hvp != NULL) != (s->hvp_mode != 0))
        return cs_error_set(err, CS_ERR_INVALID, "optimizer: the state has n = %lld, m = %d, %s; the problem n = %lld, m = %d, %s",
                            (long long)s->n, s->m, s->hvp_mode ? "HVP" : "no HVP", (long long)p->n, p->m,
                            p->hvp ? "HVP" : "no HVP");
    cs_opt_def d = *def;
    d.method = CS_OPT_NEWTON_CG;
    csi_opt_run run;
    csi_opt_run_begin(&run, p, &d, &s->track);
    cs_error e;
    cs_error_clear(&e);
    double kkt = NAN;
    if (s->phase == 0) {
        for (int64_t j = 0; j < s->n; ++j) s->z[j] = clampb(p, j, s->z[j]);
        st = csi_opt_eval(&run, s->z, &s->f, s->g, s->c, s->jac);
        if (st == CS_NOT_CONVERGED) csi_opt_stop(&run, CS_OPT_FAILED_EVALUATIONS, "the start point cannot be evaluated");
        if (st == CS_OK) {
            s->phase = 1;
            al_gradient(s, s->g, s->c, s->jac, s->f, s->w, s->G);
            s->omega = fmax(d.gtol, 0.1 * csi_opt_projected_norm(s->n, s->z, p->lower, p->upper, s->G));
            s->gnorm0 = sqrt(dot(s->n, s->G, s->G));
            lbfgs_unroll(s);
        }
    } else {
        lbfgs_unroll(s);
    }
    while (!run.done) {
        if (!check_and_update(s, &run, &kkt)) break;
        if (s->iter >= d.max_iterations) {
            csi_opt_stop(&run, CS_OPT_MAX_ITERATIONS, "max_iterations (%lld) reached", (long long)d.max_iterations);
            break;
        }
        if (!iterate(s, &run, &e)) break;
    }
    /* the KKT residual of the iterate is the report's when the iterate is the best point */
    bool at_best = s->phase == 1 && s->track.have_best &&
                   memcmp(s->track.best_z, s->z, (size_t)s->n * sizeof(double)) == 0;
    return csi_opt_finish(&run, s->iter, at_best ? kkt : NAN, z, report, err);
}

/* ---- serialization: little-endian u64 and IEEE doubles ------------------------------------------ */

typedef struct writer {
    unsigned char *buf; /* NULL: only count */
    size_t pos;
} writer;

static void put_u64(writer *w, uint64_t v)
{
    if (w->buf)
        for (int i = 0; i < 8; ++i) w->buf[w->pos + (size_t)i] = (unsigned char)(v >> (8 * i));
    w->pos += 8;
}

static void put_f64(writer *w, double v)
{
    uint64_t u;
    memcpy(&u, &v, 8);
    put_u64(w, u);
}

static void put_arr(writer *w, const double *a, size_t k)
{
    for (size_t i = 0; i < k; ++i) put_f64(w, a[i]);
}

static const char magic[8] = {'C', 'S', 'O', 'P', 'T', 'S', 'T', '1'};

/* Every saved field, in order; the reader below mirrors it. */
static void write_state(const cs_opt_state *s, writer *w)
{
    size_t n = (size_t)s->n, m = (size_t)s->m, mem = (size_t)s->mem;
    const csi_opt_track *t = &s->track;
    if (w->buf) memcpy(w->buf, magic, 8);
    w->pos += 8;
    put_u64(w, (uint64_t)s->n);
    put_u64(w, (uint64_t)s->m);
    put_u64(w, (uint64_t)s->mem);
    put_u64(w, (uint64_t)s->cg_max);
    put_u64(w, (uint64_t)s->max_failures);
    put_u64(w, (uint64_t)t->fwin);
    put_f64(w, s->radius0);
    put_f64(w, s->radius_max);
    put_f64(w, s->penalty0);
    put_u64(w, (uint64_t)s->hvp_mode);
    put_u64(w, (uint64_t)s->phase);
    put_u64(w, (uint64_t)s->iter);
    put_u64(w, (uint64_t)s->outer);
    put_f64(w, s->delta);
    put_f64(w, s->mu);
    put_f64(w, s->omega);
    put_f64(w, s->vprev);
    put_f64(w, s->f);
    put_f64(w, s->last_step);
    put_f64(w, s->gnorm0);
    put_arr(w, s->z, n);
    put_arr(w, s->g, n);
    put_arr(w, s->c, m);
    put_arr(w, s->jac, m * n);
    put_arr(w, s->lam, m);
    put_u64(w, (uint64_t)s->npairs);
    put_u64(w, (uint64_t)s->head);
    put_arr(w, s->S, mem * n);
    put_arr(w, s->Y, mem * n);
    put_u64(w, (uint64_t)t->evals);
    put_u64(w, (uint64_t)t->failed);
    put_u64(w, (uint64_t)t->consecutive);
    put_u64(w, (uint64_t)t->have_best);
    put_u64(w, (uint64_t)t->nhist);
    put_f64(w, t->best_f);
    put_f64(w, t->best_viol);
    put_arr(w, t->best_z, n);
    put_arr(w, t->best_g, n);
    put_arr(w, t->best_c, m);
    put_arr(w, t->best_jac, m * n);
    put_arr(w, t->fhist, (size_t)t->fwin + 1);
}

cs_status cs_opt_state_save(const cs_opt_state *s, unsigned char **buf, size_t *size, cs_error *err)
{
    CS_ASSERT(s && buf && size);
    *buf = NULL;
    *size = 0;
    writer w = {NULL, 0};
    write_state(s, &w);
    w.buf = cs_malloc(w.pos);
    if (!w.buf) return cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory for a %zu-byte state", w.pos);
    *size = w.pos;
    w.pos = 0;
    write_state(s, &w);
    *buf = w.buf;
    return CS_OK;
}

typedef struct reader {
    const unsigned char *buf;
    size_t size, pos;
    bool bad;
} reader;

static uint64_t get_u64(reader *r)
{
    if (r->bad || r->size - r->pos < 8) {
        r->bad = true;
        return 0;
    }
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= (uint64_t)r->buf[r->pos + (size_t)i] << (8 * i);
    r->pos += 8;
    return v;
}

static double get_f64(reader *r)
{
    uint64_t u = get_u64(r);
    double v;
    memcpy(&v, &u, 8);
    return v;
}

static void get_arr(reader *r, double *a, size_t k)
{
    if (r->bad || (r->size - r->pos) / 8 < k) {
        r->bad = true;
        return;
    }
    for (size_t i = 0; i < k; ++i) a[i] = get_f64(r);
}

cs_status cs_opt_state_load(const unsigned char *buf, size_t size, cs_opt_state **out, cs_error *err)
{
    CS_ASSERT(out);
    *out = NULL;
    if (!buf || size < 8 || memcmp(buf, magic, 8) != 0)
        return cs_error_set(err, CS_ERR_PARSE, "optimizer state: not a CSOPTST1 state (%zu bytes)", size);
    reader r = {buf, size, 8, false};
    uint64_t n = get_u64(&r), m = get_u64(&r), mem = get_u64(&r), cgm = get_u64(&r), mf = get_u64(&r), fwin = get_u64(&r);
    /* the arrays must fit in the buffer before anything is allocated */
    if (r.bad || n < 1 || n > (1u << 30) || m > (1u << 20) || mem < 1 || mem > 100 || cgm < 1 || cgm > (1u << 30) ||
        mf < 1 || mf > (1u << 30) || fwin < 1 || fwin > 100000 || (m && (double)m * (double)n > (double)size / 8) ||
        (double)mem * (double)n > (double)size / 8)
        return cs_error_set(err, CS_ERR_PARSE, "optimizer state: bad sizes (n %llu, m %llu, memory %llu) for %zu bytes",
                            (unsigned long long)n, (unsigned long long)m, (unsigned long long)mem, size);
    cs_opt_state *s = cs_calloc(1, sizeof *s);
    if (!s) return cs_error_set(err, CS_ERR_NOMEM, "optimizer: out of memory");
    s->n = (int64_t)n;
    s->m = (int)m;
    s->mem = (int)mem;
    s->cg_max = (int)cgm;
    s->max_failures = (int)mf;
    cs_status st = state_alloc(s, (int)fwin, err);
    if (st != CS_OK) {
        cs_opt_state_destroy(&s);
        return st;
    }
    csi_opt_track *t = &s->track;
    s->radius0 = get_f64(&r);
    s->radius_max = get_f64(&r);
    s->penalty0 = get_f64(&r);
    s->hvp_mode = (int64_t)get_u64(&r);
    s->phase = (int64_t)get_u64(&r);
    s->iter = (int64_t)get_u64(&r);
    s->outer = (int64_t)get_u64(&r);
    s->delta = get_f64(&r);
    s->mu = get_f64(&r);
    s->omega = get_f64(&r);
    s->vprev = get_f64(&r);
    s->f = get_f64(&r);
    s->last_step = get_f64(&r);
    s->gnorm0 = get_f64(&r);
    get_arr(&r, s->z, n);
    get_arr(&r, s->g, n);
    get_arr(&r, s->c, m);
    get_arr(&r, s->jac, m * n);
    get_arr(&r, s->lam, m);
    s->npairs = (int64_t)get_u64(&r);
    s->head = (int64_t)get_u64(&r);
    get_arr(&r, s->S, mem * n);
    get_arr(&r, s->Y, mem * n);
    t->evals = (int64_t)get_u64(&r);
    t->failed = (int64_t)get_u64(&r);
    t->consecutive = (int64_t)get_u64(&r);
    t->have_best = get_u64(&r) != 0;
    t->nhist = (int64_t)get_u64(&r);
    t->best_f = get_f64(&r);
    t->best_viol = get_f64(&r);
    get_arr(&r, t->best_z, n);
    get_arr(&r, t->best_g, n);
    get_arr(&r, t->best_c, m);
    get_arr(&r, t->best_jac, m * n);
    get_arr(&r, t->fhist, fwin + 1);
    bool ok = !r.bad && r.pos == size && s->phase <= 1 && s->hvp_mode <= 1 && s->iter >= 0 && s->outer >= 0 && s->npairs >= 0 &&
              s->npairs <= s->mem && s->head >= 0 && s->head < s->mem && t->evals >= 0 && t->failed >= 0 &&
              t->failed <= t->evals && t->consecutive >= 0 && t->nhist >= 0 && s->radius0 > 0 &&
              s->radius_max >= s->radius0 && s->penalty0 > 0 && s->delta > 0 && s->mu > 0 && s->omega >= 0 &&
              cs_all_finite(s->z, n);
    if (!ok) {
        cs_opt_state_destroy(&s);
        return cs_error_set(err, CS_ERR_PARSE, "optimizer state: truncated or inconsistent (%zu bytes)", size);
    }
    *out = s;
    return CS_OK;
}
