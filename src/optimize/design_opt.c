/* The design optimization problem: equilibrium of a design's deployed linkage, objective and adjoint
 * gradient (see include/cshell/design_opt.h; thesis §3.5, Appendix A.6). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/design_opt.h"
#include "cshell/design_terms.h"

/* LAPACK: Cholesky solve of a symmetric positive definite system. */
extern void dposv_(const char *uplo, const int *n, const int *nrhs, double *a, const int *lda, double *b,
                   const int *ldb, int *info);

cs_design_opt_def cs_design_opt_def_default(void)
{
    cs_design_opt_def d;
    memset(&d, 0, sizeof d);
    d.w_target = 1e3;
    d.attraction = 1e-5;
    d.deploy = cs_deploy_def_default();
    d.deploy.steps = 20;
    /* The start deployment pushes the layout's interior to the target's side with the bump (the
     * perturbation's sign chosen by the caller); eigen branching would take a side of the first
     * critical mode instead, which on lattice_rbf (an antisymmetric mode) gives mirror copies of one
     * upward shape for either sign. */
    d.deploy.branching = CS_DEPLOY_BRANCH_BUMP;
    d.newton = cs_newton_def_default();
    /* A trial design whose equilibrium has not converged in 200 iterations counts as failed (the
     * optimizer shortens its step). Accepted trials take 10–15 warm-started iterations; a budget of
     * 30 halves the 132-joint benchmark's time but stalls the inverse design of examples/inverse/
     * bumps.json (docs/optimize.md "Equilibrium budget"). */
    d.newton.max_iter = 200;
    return d;
}

struct cs_design_opt {
    cs_design *d;
    cs_linkage *lk;
    cs_joint_potential target, attract; /* F, and A = ka F (ctx: this problem) */
    cs_design_opt_def def;
    int64_t nq, np, nr, n, nj, abar;
    double ka, yv0, l0, E0;
    cs_newton *newton;
    cs_linkage_snapshot *snap;  /* the last good equilibrium */
    double *q_last, *p_last, *p_new, alpha_last;
    bool factor_valid;          /* the solver's last factorization is at the snapshot's state */
    bool have_gradient;         /* the last evaluation computed the adjoint (dJ/dp in gp_total) */
    double *gp_total;           /* dJ/dp of the last gradient */
    double *min_chord;          /* nsegments: twice the largest stacking offset at the segment's joints */
    /* scratch */
    double *r, *dp, *c, *y, *x, *gx, *lam, *hl, *gp, *gpt, *gqt, *unit, *joints, *gj, *qt, *gq2, *hb;
};

/* A = ka F: the equilibrium's attraction to the target. */
static cs_status attraction_eval(void *ctx, const double *joints, double *e, double *g, double *h, cs_error *err)
{
    cs_design_opt *o = ctx;
    double f = 0;
    double *gt = g ? o->gj : NULL;
    if (gt) memset(gt, 0, sizeof(double) * 3 * (size_t)o->nj);
    cs_status st = o->target.eval(o->target.ctx, joints, &f, gt, h, err);
    if (st != CS_OK) return st;
    *e = o->ka * f;
    for (int64_t i = 0; g && i < 3 * o->nj; ++i) g[i] += o->ka * gt[i];
    for (int64_t i = 0; h && i < 9 * o->nj; ++i) h[i] *= o->ka;
    return CS_OK;
}

/* F and (optionally) its gradient at the joint positions of state q. */
static cs_status fitting(cs_design_opt *o, const double *q, double *f, double *grad, cs_error *err)
{
    for (int64_t j = 0; j < o->nj; ++j)
        for (int c = 0; c < 3; ++c) o->joints[3 * j + c] = q[cs_linkage_joint_var(o->lk, j) + CS_LINKAGE_P + c];
    if (grad) memset(grad, 0, sizeof(double) * 3 * (size_t)o->nj);
    *f = 0;
    return o->target.eval(o->target.ctx, o->joints, f, grad, NULL, err);
}

static double bbox_diagonal(const cs_linkage *lk, const double *q)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, s = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) {
            double v = q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c];
            lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
        }
    for (int c = 0; c < 3; ++c) s += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return sqrt(s);
}

/* Y V0 = Σ EA l̄ over the rod edges (the thesis' energy scale). */

/* Equilibrium from the linkage's state moved to q0 (in/out); stable and converged, else a status.
 * at_state: q is an equilibrium already (a restored one): factor there without iterating. */
static cs_status align_to_target(cs_design_opt *o, double *q, cs_error *err);

/* Newton iterations after which a solve stops to place its state rigidly on the target and goes on
 * (of 4, 5, 8 and 12, 8 took the fewest Newton iterations over 20 optimizer iterations of lattice_rbf
 * towards a dome: 390, 356, 349 and 415). */
#define ALIGN_AFTER 8

/* The equilibrium from q (or, at_state, only the factorization at q). A solve that has not converged
 * after ALIGN_AFTER iterations is usually creeping along the attraction's soft rigid modes (each full
 * step turns the rods only to first order and stretches them, so the line search cuts it to an
 * eighth, for a hundred iterations): it stops there, moves the state rigidly to where the attraction
 * balances (align_to_target) and goes on with the rest of its budget. */
static cs_status solve_at(cs_design_opt *o, double *q, bool at_state, int *iterations, cs_error *err)
{
    cs_newton_report rep;
    const cs_newton_def *nd = &o->def.newton;
    cs_status st;
    int used = 0;
    if (at_state) {
        st = cs_newton_factor_at(o->newton, q, &rep, err);
    } else {
        bool split = nd->max_iter > ALIGN_AFTER;
        st = split ? cs_newton_set_stopping(o->newton, ALIGN_AFTER, nd->gtol_rel, nd->gtol_abs, err) : CS_OK;
        if (st == CS_OK) st = cs_newton_solve(o->newton, q, &rep, err);
        /* the same absolute tolerance as one solve from the start: gtol_rel of its first gradient */
        double gtol = fmax(nd->gtol_abs, nd->gtol_rel * rep.grad_norm0);
        while (split && st == CS_NOT_CONVERGED && rep.status == CS_NOT_CONVERGED && rep.iterations >= ALIGN_AFTER &&
               used + rep.iterations < nd->max_iter) {
            used += rep.iterations;
            int next = nd->max_iter - used < ALIGN_AFTER ? nd->max_iter - used : ALIGN_AFTER;
            st = align_to_target(o, q, err);
            if (st == CS_OK) st = cs_newton_set_stopping(o->newton, next, 0, gtol, err);
            if (st == CS_OK) st = cs_newton_solve(o->newton, q, &rep, err);
        }
        if (split) {
            cs_status s2 = cs_newton_set_stopping(o->newton, nd->max_iter, nd->gtol_rel, nd->gtol_abs, err);
            if (st == CS_OK) st = s2;
        }
    }
    if (iterations) *iterations = used + rep.iterations;
    if (st != CS_OK) return st;
    if (rep.status != CS_OK || !rep.stable)
        return cs_error_set(err, CS_NOT_CONVERGED, "design optimization: equilibrium %s after %d iterations",
                            rep.status != CS_OK ? cs_status_name(rep.status) : "unstable", rep.iterations);
    return CS_OK;
}

static cs_status solve(cs_design_opt *o, double *q, int *iterations, cs_error *err)
{
    return solve_at(o, q, false, iterations, err);
}

/* Elastic energy at the linkage's state: the total less the attraction. */
static double elastic_energy(cs_design_opt *o, cs_error *err, cs_status *st)
{
    const double *q = cs_linkage_state(o->lk);
    double f = 0;
    *st = fitting(o, q, &f, NULL, err);
    return cs_linkage_energy(o->lk, q, NULL) - o->ka * f;
}

/* The chord limits of chords_hold_offsets, from the linkage's stacking offsets. */
static cs_status make_min_chords(cs_design_opt *o, cs_error *err)
{
    int64_t ns = cs_design_nsegments(o->d);
    if (!(o->min_chord = cs_malloc(sizeof(double) * (size_t)(ns > 0 ? ns : 1))))
        return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
    for (int64_t s = 0; s < ns; ++s) {
        int64_t curve, n[2];
        cs_design_segment(o->d, s, &curve, &n[0], &n[1]);
        o->min_chord[s] = 0;
        for (int e = 0; e < 2; ++e) {
            int64_t j = cs_design_node_joint(o->d, n[e]);
            double off[2] = {0, 0};
            if (j >= 0) cs_linkage_joint_offsets(o->lk, j, off);
            o->min_chord[s] = fmax(o->min_chord[s], 2 * fmax(fabs(off[0]), fabs(off[1])));
        }
    }
    return CS_OK;
}

/* Whether every segment's chord at q still holds the stacking offsets at its joints: a linkage
 * refuses a segment shorter than twice an offset (the two beams' sections would overlap), so a
 * design there has no linkage to write and cannot be evaluated. */
static bool chords_hold_offsets(const cs_design_opt *o, const double *q)
{
    for (int64_t s = 0; s < cs_design_nsegments(o->d); ++s) {
        int64_t curve, a, b;
        cs_design_segment(o->d, s, &curve, &a, &b);
        if (!(hypot(q[2 * b] - q[2 * a], q[2 * b + 1] - q[2 * a + 1]) >= o->min_chord[s])) return false;
    }
    return true;
}

static cs_status alloc_work(cs_design_opt *o, cs_error *err)
{
    size_t n = (size_t)o->n, np = (size_t)o->np, nq = (size_t)o->nq, nr = (size_t)o->nr, nj = (size_t)o->nj;
    o->q_last = cs_malloc(sizeof(double) * (4 * nq + 6 * np + nr + 7 * n + 15 * nj + 1));
    if (!o->q_last) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    o->p_last = o->q_last + nq, o->p_new = o->p_last + np, o->dp = o->p_new + np, o->gp = o->dp + np;
    o->gpt = o->gp + np, o->gp_total = o->gpt + np, o->r = o->gp_total + np, o->c = o->r + nr, o->y = o->c + n, o->x = o->y + n, o->gx = o->x + n, o->lam = o->gx + n;
    o->hl = o->lam + n, o->unit = o->hl + n, o->gqt = o->unit + n, o->joints = o->gqt + nq, o->gj = o->joints + 3 * nj;
    o->qt = o->gj + 3 * nj, o->gq2 = o->qt + nq, o->hb = o->gq2 + nq;
    return CS_OK;
}

/* Release the pinned joint (the attraction removes the rigid motion instead). */
static cs_status release_pin(cs_linkage *lk, cs_error *err)
{
    const bool *fixed = cs_linkage_fixed(lk);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 6; ++c) {
            int64_t v = cs_linkage_joint_var(lk, j) + c;
            if (fixed[v]) {
                cs_status st = cs_linkage_set_fixed(lk, v, false, err);
                if (st != CS_OK) return st;
            }
        }
    return CS_OK;
}

/* R = exp([r]×) (Rodrigues), row-major. */
static void rotation_matrix(const double r[3], double R[9])
{
    double phi = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), K[9] = {0, -r[2], r[1], r[2], 0, -r[0], -r[1], r[0], 0};
    double a = phi > 0 ? sin(phi) / phi : 1, b = phi > 0 ? (1 - cos(phi)) / (phi * phi) : 0.5;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            double k2 = 0;
            for (int m = 0; m < 3; ++m) k2 += K[3 * i + m] * K[3 * m + j];
            R[3 * i + j] = (i == j) + a * K[3 * i + j] + b * k2;
        }
}

static void apply_rotation(const double R[9], const double v[3], double out[3])
{
    for (int i = 0; i < 3; ++i) out[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

/* The segment's own vertices (nv: N + 1 less the two vertices of each joint edge, the first 3 nv of its
 * variables) and own edges (the first and last edges are joint edges where a joint is). */
static int64_t own_vertices(const cs_linkage *lk, int64_t s, cs_linkage_segment_info *si, int64_t *e0, int64_t *e1)
{
    cs_linkage_segment(lk, s, si);
    int64_t ne = cs_rod_nedges(cs_linkage_segment_rod(lk, s));
    *e0 = si->joint_start >= 0, *e1 = si->joint_end >= 0 ? ne - 1 : ne;
    return ne + 1 - 2 * ((si->joint_start >= 0) + (si->joint_end >= 0));
}

/* The rigid motion x ← R (x − c) + c + t of linkage state q (R = exp([r]×)): the joints' p and the
 * segments' own vertices move, the joints turn by ω = r, and every own edge's material angle turns
 * with it: the stored reference frames follow a new tangent by parallel transport, which differs from
 * the rotation by a twist about the tangent (for an edge along the axis, by the whole angle), so θ
 * takes the angle from the transported d1 to R d1 (Bergou et al. 2010, §4). The frames are then
 * transported to the new state (cs_linkage_set_state); a turn should be small (a degree). */
static cs_status move_state(cs_design_opt *o, double *q, const double c[3], const double r[3], const double t[3],
                            cs_error *err)
{
    cs_linkage *lk = o->lk;
    double R[9];
    rotation_matrix(r, R);
    int64_t ns = cs_linkage_nsegments(lk), nx = 0;
    for (int64_t s = 0; s < ns; ++s) nx = nx > cs_rod_nvars(cs_linkage_segment_rod(lk, s)) ? nx : cs_rod_nvars(cs_linkage_segment_rod(lk, s));
    double *x = cs_malloc(sizeof(double) * (size_t)(2 * nx + o->n)), *xn = x + nx, *qo = xn + nx;
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
    memcpy(qo, q, sizeof(double) * (size_t)o->n);
    for (int64_t j = 0; j < o->nj; ++j) {
        double *p = q + cs_linkage_joint_var(lk, j) + CS_LINKAGE_P, d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
        apply_rotation(R, d, p);
        for (int i = 0; i < 3; ++i) p[i] += c[i] + t[i], p[CS_LINKAGE_OMEGA + i] = r[i];
    }
    for (int64_t s = 0; s < ns; ++s) {
        cs_linkage_segment_info si;
        int64_t e0, e1, nv = own_vertices(lk, s, &si, &e0, &e1);
        for (int64_t v = 0; v < nv; ++v) {
            double *p = q + si.var_offset + 3 * v, d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
            apply_rotation(R, d, p);
            for (int i = 0; i < 3; ++i) p[i] += c[i] + t[i];
        }
    }
    cs_status st = CS_OK;
    for (int64_t s = 0; s < ns && st == CS_OK; ++s) {
        cs_linkage_segment_info si;
        int64_t e0, e1, nv = own_vertices(lk, s, &si, &e0, &e1);
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        if (!cs_linkage_rod_state(lk, qo, s, x) || !cs_linkage_rod_state(lk, q, s, xn)) {
            st = cs_error_set(err, CS_ERR_NUMERIC, "design optimization: degenerate segment %lld while aligning the "
                              "deployed state with the target", (long long)s);
            break;
        }
        for (int64_t e = e0; e < e1; ++e) {
            double to[3], d1o[3], d2[3], tn[3], d1n[3], want[3], cr[3];
            cs_rod_material_frame(rod, x, e, to, d1o, d2);
            cs_rod_material_frame(rod, xn, e, tn, d1n, d2);
            apply_rotation(R, d1o, want);
            cr[0] = d1n[1] * want[2] - d1n[2] * want[1], cr[1] = d1n[2] * want[0] - d1n[0] * want[2];
            cr[2] = d1n[0] * want[1] - d1n[1] * want[0];
            double dth = atan2(tn[0] * cr[0] + tn[1] * cr[1] + tn[2] * cr[2],
                               d1n[0] * want[0] + d1n[1] * want[1] + d1n[2] * want[2]);
            q[si.var_offset + 3 * nv + (e - e0)] += dth;
        }
    }
    cs_free(x);
    return st == CS_OK ? cs_linkage_set_state(lk, q, err) : st;
}

/* One Gauss–Newton step of the rigid motion (r, t) about the joints' centroid c that brings the
 * joints onto the target: the 6 × 6 system Σ Jᵀ h J (r, t) = −Σ Jᵀ g with J_j = [−[x_j − c]× | I]
 * from the target's gradient g_j and Hessian blocks h_j. False when the target fixes no motion. */
static bool rigid_step(cs_design_opt *o, const double *q, double *h, double c[3], double r[3], double t[3],
                       cs_status *st, cs_error *err)
{
    double f = 0, A[36] = {0}, rhs[6] = {0};
    memset(c, 0, 3 * sizeof(double));
    for (int64_t j = 0; j < o->nj; ++j)
        for (int k = 0; k < 3; ++k) {
            o->joints[3 * j + k] = q[cs_linkage_joint_var(o->lk, j) + CS_LINKAGE_P + k];
            c[k] += o->joints[3 * j + k] / (double)o->nj;
        }
    memset(o->gj, 0, sizeof(double) * 3 * (size_t)o->nj);
    memset(h, 0, sizeof(double) * 9 * (size_t)o->nj);
    if ((*st = o->target.eval(o->target.ctx, o->joints, &f, o->gj, h, err)) != CS_OK) return false;
    for (int64_t j = 0; j < o->nj; ++j) {
        const double *x = o->joints + 3 * j, *g = o->gj + 3 * j, *hj = h + 9 * j;
        double d[3] = {x[0] - c[0], x[1] - c[1], x[2] - c[2]}, J[18]; /* 3 × 6, row-major */
        double D[9] = {0, d[2], -d[1], -d[2], 0, d[0], d[1], -d[0], 0}; /* −[d]× */
        for (int i = 0; i < 3; ++i)
            for (int k = 0; k < 3; ++k) J[6 * i + k] = D[3 * i + k], J[6 * i + 3 + k] = i == k;
        for (int a = 0; a < 6; ++a) {
            for (int i = 0; i < 3; ++i) rhs[a] -= J[6 * i + a] * g[i];
            for (int b = 0; b < 6; ++b)
                for (int i = 0; i < 3; ++i)
                    for (int k = 0; k < 3; ++k) A[6 * a + b] += J[6 * i + a] * hj[3 * i + k] * J[6 * k + b];
        }
    }
    double tr = 0;
    for (int a = 0; a < 6; ++a) tr += A[7 * a];
    for (int a = 0; a < 6; ++a) A[7 * a] += 1e-9 * tr; /* a motion the target does not fix stays put */
    int n = 6, nrhs = 1, info = 1;
    if (tr > 0 && isfinite(tr)) dposv_("L", &n, &nrhs, A, &n, rhs, &n, &info);
    if (info != 0) return false;
    memcpy(r, rhs, 3 * sizeof(double)), memcpy(t, rhs + 3, 3 * sizeof(double));
    return true;
}

/* Move the deployed state rigidly onto the target before the attraction takes over. Only the start
 * of the equilibrium solve changes, not the equilibrium: from a state turned or shifted off the
 * target, Newton would have to find the rigid motion along the attraction's soft modes, where every
 * full step stretches the rods (the linear step turns them only to first order) and the line search
 * cuts it to a few percent (200 iterations without converging on a 132-joint lattice). Turns go in
 * steps of at most 1°: the segments' transported frames then follow the rotation, their twist
 * defect falling as the square of a step. */
static cs_status align_to_target(cs_design_opt *o, double *q, cs_error *err)
{
    double *h = cs_malloc(sizeof(double) * 9 * (size_t)o->nj);
    if (!h) return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
    cs_status st = CS_OK;
    double l0 = bbox_diagonal(o->lk, q), c[3], r[3], t[3];
    for (int it = 0; it < 30 && rigid_step(o, q, h, c, r, t, &st, err); ++it) {
        double phi = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), tn = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
        double cap = fmin(1.0, 10 * CS_DEG / fmax(phi, 1e-300)); /* at most 10° per step */
        int turns = (int)ceil(cap * phi / CS_DEG);
        if (turns < 1) turns = 1;
        for (int k = 0; k < 3; ++k) r[k] *= cap / turns, t[k] *= cap / turns;
        for (int k = 0; k < turns && st == CS_OK; ++k) {
            st = move_state(o, q, c, r, t, err);
            for (int i = 0; i < 3; ++i) c[i] += t[i];
        }
        if (st != CS_OK || (phi < 1e-8 && tn < 1e-9 * l0)) break;
    }
    cs_free(h);
    return st;
}

/* Whether a joint's position or rotation is fixed (a pinned joint; ᾱ is fixed in any case). */
static bool has_pin(const cs_linkage *lk)
{
    const bool *fixed = cs_linkage_fixed(lk);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 6; ++c)
            if (fixed[cs_linkage_joint_var(lk, j) + c]) return true;
    return false;
}

/* Deploy to alpha. A pinned linkage deploys as `cshell deploy` does (the pin holds the rigid motion),
 * then the pin gives way to the attraction: attracting the flat sheet during the deployment makes
 * every step pull it across to the target with a stiffness of 1e-5, which the first steps' Newton
 * solves crawl through (or fail: a 132-joint lattice below a dome, 1000 iterations at the flat
 * angle). Without a pin the attraction, scaled for the flat joints, holds it from the start. */
enum { START_ITERATIONS = 200 };

static cs_status start(cs_design_opt *o, double alpha, cs_error *err)
{
    double *q = o->x;
    memcpy(q, cs_linkage_state(o->lk), sizeof(double) * (size_t)o->n);
    double l0 = bbox_diagonal(o->lk, q);
    if (!(l0 > 0)) return cs_error_set(err, CS_ERR_INVALID, "design optimization: the joints span no length");
    o->ka = o->def.attraction * o->yv0 / (l0 * l0);
    bool pinned = has_pin(o->lk);
    cs_status st = pinned ? CS_OK : cs_linkage_set_joint_potential(o->lk, &o->attract, err);
    if (st != CS_OK) return st;
    if (fabs(q[o->abar] - alpha) > 1e-12) {
        cs_deploy_def dd = o->def.deploy;
        dd.target_angle = alpha;
        st = cs_linkage_deploy(o->lk, q, &dd, NULL, err);
        if (st != CS_OK) {
            char msg[CS_ERROR_MSG_LEN];
            snprintf(msg, sizeof msg, "%s", err ? err->message : cs_status_name(st));
            return cs_error_set(err, st < 0 ? st : CS_NOT_CONVERGED, "design optimization: start deployment: %s", msg);
        }
    }
    if (pinned && ((st = release_pin(o->lk, err)) != CS_OK ||
                   (st = cs_linkage_set_joint_potential(o->lk, &o->attract, err)) != CS_OK))
        return st;
    if ((st = align_to_target(o, q, err)) != CS_OK) return st;
    o->l0 = bbox_diagonal(o->lk, q);
    o->ka = o->def.attraction * o->yv0 / (o->l0 * o->l0);
    cs_model model = cs_linkage_model(o->lk);
    if (!(o->newton = cs_newton_create(&model, cs_linkage_fixed(o->lk), &o->def.newton, err)))
        return err ? err->status : CS_ERR_NOMEM;
    /* the start equilibrium is no trial: it keeps at least the default budget when the trials get a
     * smaller one (a 4 x 4 inverse-design grid needed more than 30 iterations here) */
    int budget = o->def.newton.max_iter;
    o->def.newton.max_iter = budget > START_ITERATIONS ? budget : START_ITERATIONS;
    st = solve(o, q, NULL, err);
    o->def.newton.max_iter = budget;
    if (st != CS_OK) return st;
    o->E0 = elastic_energy(o, err, &st);
    if (st == CS_OK && !(o->E0 > 0))
        st = cs_error_set(err, CS_ERR_INVALID, "design optimization: the start state has no elastic energy (%g J): "
                          "nothing to scale the objective by", o->E0);
    if (st == CS_OK && !(o->snap = cs_linkage_snapshot_create(o->lk, err))) st = err ? err->status : CS_ERR_NOMEM;
    o->alpha_last = alpha, o->factor_valid = true;
    cs_linkage_params_get(o->lk, o->p_last);
    return st;
}

cs_design_opt *cs_design_opt_create(cs_design *d, const double *q0, cs_linkage *lk, double alpha,
                                    const cs_joint_potential *target, const cs_design_opt_def *def, cs_error *err)
{
    if (!d || !q0 || !lk || !target || !target->eval) {
        cs_error_set(err, CS_ERR_INVALID, "design optimization: NULL design, q0, linkage or target");
        return NULL;
    }
    cs_design_opt_def df = def ? *def : cs_design_opt_def_default();
    if (!(df.w_target >= 0 && isfinite(df.w_target)) || !(df.attraction > 0 && isfinite(df.attraction)) ||
        df.nterms < 0 || (df.nterms > 0 && !df.terms) || !(alpha > 0 && alpha < CS_PI)) {
        cs_error_set(err, CS_ERR_INVALID, "design optimization: invalid options (weights, terms or angle)");
        return NULL;
    }
    if (cs_linkage_average_angle_index(lk) < 0) {
        cs_error_set(err, CS_ERR_INVALID, "design optimization: the linkage must use average-angle variables");
        return NULL;
    }
    cs_design_opt *o = cs_calloc(1, sizeof *o);
    if (!o) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    o->d = d, o->lk = lk, o->target = *target, o->def = df;
    o->attract = (cs_joint_potential){o, attraction_eval};
    o->nq = cs_design_nvars(d), o->np = cs_linkage_nparams(lk), o->n = cs_linkage_nvars(lk);
    o->nj = cs_linkage_njoints(lk), o->abar = cs_linkage_average_angle_index(lk);
    o->nr = cs_design_rest_nparams(d, cs_rod_nedges(cs_linkage_segment_rod(lk, 0)));
    cs_status st = alloc_work(o, err);
    if (st == CS_OK && o->nr != o->np + 3 * o->nj)
        st = cs_error_set(err, CS_ERR_INVALID, "design optimization: the linkage (%lld rest parameters) is not the "
                          "design's (%lld)", (long long)o->np, (long long)(o->nr - 3 * o->nj));
    if (st == CS_OK) memcpy(o->q_last, q0, sizeof(double) * (size_t)o->nq);
    if (st == CS_OK) o->yv0 = cs_linkage_stiffness_volume(lk);
    if (st == CS_OK) st = make_min_chords(o, err);
    if (st == CS_OK) st = start(o, alpha, err);
    if (st != CS_OK) cs_design_opt_destroy(&o);
    return o;
}

void cs_design_opt_destroy(cs_design_opt **op)
{
    if (!op || !*op) return;
    cs_design_opt *o = *op;
    if (o->lk) cs_linkage_set_joint_potential(o->lk, NULL, NULL);
    cs_newton_destroy(&o->newton);
    cs_linkage_snapshot_destroy(&o->snap);
    cs_free(o->q_last);
    cs_free(o->min_chord);
    cs_free(o);
    *op = NULL;
}

int64_t cs_design_opt_nvars(const cs_design_opt *o) { return o->nq; }
double cs_design_opt_energy0(const cs_design_opt *o) { return o->E0; }
double cs_design_opt_length(const cs_design_opt *o) { return o->l0; }
cs_linkage *cs_design_opt_linkage(const cs_design_opt *o) { return o->lk; }
const double *cs_design_opt_last_q(const cs_design_opt *o) { return o->q_last; }
double cs_design_opt_last_alpha(const cs_design_opt *o) { return o->alpha_last; }

/* ---------------------------------------------------------------------------------- */
/* Evaluation */

/* y = H_ff⁻¹ b_f (the solver's last factorization; fixed entries of b ignored). */
static cs_status back_solve(cs_design_opt *o, double *b, double *y, cs_error *err)
{
    const bool *fixed = cs_linkage_fixed(o->lk);
    for (int64_t i = 0; i < o->n; ++i)
        if (fixed[i]) b[i] = 0;
    return cs_newton_solve_last(o->newton, b, y, err);
}

/* hl = H e_ᾱ (the full Hessian's column of ᾱ at the last point). */
static void alpha_column(cs_design_opt *o)
{
    memset(o->unit, 0, sizeof(double) * (size_t)o->n);
    o->unit[o->abar] = 1;
    cs_sparse_matvec(cs_newton_hessian(o->newton), o->unit, o->hl);
}

/* Start point x of the solve for (p, alpha): the last equilibrium moved by its first-order sensitivity,
 * δx_f = −H⁻¹ (∂²E/∂x_f∂p δp + H_fᾱ δᾱ) (at the old rest parameters, before they change). */
static cs_status predict(cs_design_opt *o, const double *p, double alpha, bool *predicted, cs_error *err)
{
    const double *q = cs_linkage_state(o->lk);
    memcpy(o->x, q, sizeof(double) * (size_t)o->n);
    *predicted = false;
    if (o->factor_valid) {
        double da = alpha - o->alpha_last;
        for (int64_t i = 0; i < o->np; ++i) o->dp[i] = p[i] - o->p_last[i];
        cs_status st = cs_linkage_mixed_jvp(o->lk, q, o->dp, o->c, err);
        if (st != CS_OK) return st;
        alpha_column(o);
        for (int64_t i = 0; i < o->n; ++i) o->c[i] = -(o->c[i] + o->hl[i] * da);
        if (back_solve(o, o->c, o->y, err) == CS_OK && cs_all_finite(o->y, (size_t)o->n)) {
            for (int64_t i = 0; i < o->n; ++i) o->x[i] += o->y[i];
            *predicted = true;
        }
    }
    o->x[o->abar] = alpha;
    return CS_OK;
}

/* Back to the last good equilibrium (and a fresh factorization there). */
static void restore(cs_design_opt *o)
{
    cs_linkage_snapshot_restore(o->snap, o->lk);
    cs_linkage_params_set(o->lk, o->p_last, NULL);
    memcpy(o->x, cs_linkage_state(o->lk), sizeof(double) * (size_t)o->n);
    o->factor_valid = solve_at(o, o->x, true, NULL, NULL) == CS_OK; /* an equilibrium: factor it, exactly */
}

/* The design terms: value, and gradients accumulated into gq, gp (weighted). */
static cs_status terms_eval(cs_design_opt *o, const double *q, const double *p, double *value, double *gq,
                            double *gp, cs_error *err)
{
    *value = 0;
    for (int k = 0; k < o->def.nterms; ++k) {
        const cs_design_term *t = &o->def.terms[k];
        double v = 0, w = t->weight;
        if (gq) memset(o->gqt, 0, sizeof(double) * (size_t)o->nq), memset(o->gpt, 0, sizeof(double) * (size_t)o->np);
        cs_status st = t->eval(t->ctx, q, p, &v, gq ? o->gqt : NULL, gq ? o->gpt : NULL, err);
        if (st != CS_OK) return st;
        *value += w * v;
        for (int64_t i = 0; gq && i < o->nq; ++i) gq[i] += w * o->gqt[i];
        for (int64_t i = 0; gq && i < o->np; ++i) gp[i] += w * o->gpt[i];
    }
    return CS_OK;
}

/* gq = (∂p/∂q)ᵀ gp, the rest map's joint-position block carrying nothing. */
static cs_status rest_vjp_params(cs_design_opt *o, const double *q, const double *gp, double *gq, cs_error *err)
{
    memcpy(o->r, gp, sizeof(double) * (size_t)o->np);
    memset(o->r + o->np, 0, sizeof(double) * 3 * (size_t)o->nj);
    return cs_design_rest_vjp(o->d, q, o->r, o->nr, gq, err);
}

/* The adjoint of a function f(x*, p) of the solved equilibrium (design note, Appendix A.6): with
 * gx = ∂f/∂x (n entries; consumed, its fixed entries are zeroed) and gp = ∂f/∂p (np entries, in/out),
 * one back-solve H_ff λ = ∂f/∂x_f gives gp ← gp − λᵀ ∂²E/∂x_f∂p and *g_alpha = ∂f/∂ᾱ − λᵀ H_fᾱ. */
static cs_status adjoint(cs_design_opt *o, double *gx, double *gp, double *g_alpha, cs_error *err)
{
    const double *x = cs_linkage_state(o->lk);
    double direct = gx[o->abar];
    cs_status st = back_solve(o, gx, o->lam, err);
    if (st == CS_OK) st = cs_linkage_mixed_vjp(o->lk, x, o->lam, o->r, err);
    if (st != CS_OK) return st;
    for (int64_t i = 0; i < o->np; ++i) gp[i] -= o->r[i];
    cs_sparse_matvec(cs_newton_hessian(o->newton), o->lam, o->hl);
    *g_alpha = direct - o->hl[o->abar];
    return CS_OK;
}

/* dJ/dq and dJ/dᾱ at the solved state (design note). gq receives the q-gradient of the design terms
 * first; gp their p-gradient. */
static cs_status adjoint_gradient(cs_design_opt *o, const double *q, double *gq, double *g_alpha, cs_error *err)
{
    const double *x = cs_linkage_state(o->lk);
    double f;
    cs_status st = cs_linkage_gradient(o->lk, x, o->gx, err);
    if (st == CS_OK) st = fitting(o, x, &f, o->gj, err);
    if (st != CS_OK) return st;
    /* ∂J/∂x = g_E/E0 + w_T/l0² ∇F, with g_E the total gradient less the attraction's. */
    double wT = o->def.w_target / (o->l0 * o->l0);
    for (int64_t i = 0; i < o->n; ++i) o->gx[i] /= o->E0;
    for (int64_t j = 0; j < o->nj; ++j)
        for (int c = 0; c < 3; ++c)
            o->gx[cs_linkage_joint_var(o->lk, j) + CS_LINKAGE_P + c] += (wT - o->ka / o->E0) * o->gj[3 * j + c];
    /* dJ/dp = (1/E0) ∂E/∂p + ∂R/∂p − λᵀ ∂²E/∂x∂p, dJ/dᾱ = τ/E0 − λᵀ H_fᾱ; the rest map's joint positions
     * carry no gradient. */
    if ((st = cs_linkage_param_gradient(o->lk, x, o->r, err)) != CS_OK) return st;
    for (int64_t i = 0; i < o->np; ++i) o->gp[i] += o->r[i] / o->E0;
    if ((st = adjoint(o, o->gx, o->gp, g_alpha, err)) != CS_OK) return st;
    memcpy(o->gp_total, o->gp, sizeof(double) * (size_t)o->np);
    o->have_gradient = true;
    if ((st = rest_vjp_params(o, q, o->gp, o->gqt, err)) != CS_OK) return st;
    for (int64_t i = 0; i < o->nq; ++i) gq[i] += o->gqt[i];
    return CS_OK;
}

static cs_status evaluate(cs_design_opt *o, const double *q, double alpha, bool at_state, cs_design_opt_eval *ev,
                          double *gq, double *g_alpha, cs_error *err)
{
    cs_design_opt_eval e;
    memset(&e, 0, sizeof e);
    if (!o || !q || (gq && !g_alpha)) return cs_error_set(err, CS_ERR_INVALID, "design optimization: NULL argument");
    if (!cs_all_finite(q, (size_t)o->nq) || !(alpha > 0 && alpha < CS_PI))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: design variables or angle out of range");
    if (!chords_hold_offsets(o, q)) return CS_NOT_CONVERGED;
    cs_status st = cs_design_rest_params(o->d, q, o->nr, o->r, err);
    if (st != CS_OK) return st;
    memcpy(o->p_new, o->r, sizeof(double) * (size_t)o->np);
    if ((st = predict(o, o->p_new, alpha, &e.predicted, err)) != CS_OK) return st;
    if ((st = cs_linkage_params_set(o->lk, o->p_new, err)) != CS_OK) return st;
    st = solve_at(o, o->x, at_state, &e.newton_iterations, err);
    if (st != CS_OK) {
        o->have_gradient = false;
        restore(o);
        return st < 0 ? st : CS_NOT_CONVERGED;
    }
    memcpy(o->p_last, o->p_new, sizeof(double) * (size_t)o->np);
    o->have_gradient = false;
    memcpy(o->q_last, q, sizeof(double) * (size_t)o->nq);
    o->alpha_last = alpha, o->factor_valid = true;
    cs_linkage_snapshot_save(o->snap, o->lk);
    const double *x = cs_linkage_state(o->lk);
    double f;
    e.energy = elastic_energy(o, err, &st);
    if (st == CS_OK) st = fitting(o, x, &f, NULL, err);
    if (gq) memset(gq, 0, sizeof(double) * (size_t)o->nq), memset(o->gp, 0, sizeof(double) * (size_t)o->np);
    if (st == CS_OK) st = terms_eval(o, q, o->p_last, &e.regularization, gq, o->gp, err);
    if (st != CS_OK) return st;
    e.energy_term = e.energy / o->E0;
    e.target_term = o->def.w_target * f / (o->l0 * o->l0);
    e.objective = e.energy_term + e.target_term + e.regularization;
    if (gq && (st = adjoint_gradient(o, q, gq, g_alpha, err)) != CS_OK) return st;
    if (ev) *ev = e;
    return CS_OK;
}

cs_status cs_design_opt_evaluate(cs_design_opt *o, const double *q, double alpha, cs_design_opt_eval *ev,
                                 double *gq, double *g_alpha, cs_error *err)
{
    return evaluate(o, q, alpha, false, ev, gq, g_alpha, err);
}

cs_status cs_design_opt_stress(cs_design_opt *o, const cs_stress_material *materials, double exponent, double *value,
                               double *max, double *gq, double *g_alpha, cs_error *err)
{
    if (!o || !materials || !value || (gq && !g_alpha))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization stress: NULL argument");
    if (gq && !o->factor_valid)
        return cs_error_set(err, CS_ERR_INVALID, "design optimization stress: no factorization of the last equilibrium");
    const double *x = cs_linkage_state(o->lk);
    /* ∂S/∂x into gx and ∂S/∂p into gp, then the adjoint and the rest map (header note) */
    cs_status st = cs_linkage_von_mises_pnorm(o->lk, x, materials, exponent, value, max, gq ? o->gx : NULL,
                                              gq ? o->gp : NULL, err);
    if (st != CS_OK || !gq) return st;
    if ((st = adjoint(o, o->gx, o->gp, g_alpha, err)) != CS_OK) return st;
    return rest_vjp_params(o, o->q_last, o->gp, gq, err);
}

/* ---------------------------------------------------------------------------------- */
/* Hessian-vector products (header note) */

/* The rest map's curvature along v contracted with dJ/dp: d/dε [(∂p/∂q)(q + ε v)ᵀ dJ/dp], by central
 * differences of the VJP (step relative to the design's size), added into hq. */
static cs_status map_curvature(cs_design_opt *o, const double *vq, double *hq, cs_error *err)
{
    double vn = 0, qn = 0;
    for (int64_t i = 0; i < o->nq; ++i) vn = fmax(vn, fabs(vq[i])), qn = fmax(qn, fabs(o->q_last[i]));
    if (!(vn > 0)) return CS_OK;
    double eps = 1e-6 * fmax(qn, o->l0) / vn;
    for (int side = 0; side < 2; ++side) {
        for (int64_t i = 0; i < o->nq; ++i) o->qt[i] = o->q_last[i] + (side ? -eps : eps) * vq[i];
        cs_status st = rest_vjp_params(o, o->qt, o->gp_total, side ? o->gqt : o->gq2, err);
        if (st != CS_OK) return st;
    }
    for (int64_t i = 0; i < o->nq; ++i) hq[i] += (o->gq2[i] - o->gqt[i]) / (2 * eps);
    return CS_OK;
}

cs_status cs_design_opt_hvp(cs_design_opt *o, const double *vq, double v_alpha, double *hq, double *h_alpha,
                            cs_error *err)
{
    if (!o || !vq || !hq || !h_alpha) return cs_error_set(err, CS_ERR_INVALID, "design optimization HVP: NULL argument");
    if (!o->have_gradient || !o->factor_valid)
        return cs_error_set(err, CS_ERR_INVALID, "design optimization HVP: evaluate the gradient first");
    cs_linkage *lk = o->lk;
    const double *x = cs_linkage_state(lk);
    const cs_sparse *H = cs_newton_hessian(o->newton);
    /* δp = (∂p/∂q) vq; δx = −H⁻¹ (∂²E/∂x∂p δp + H_·ᾱ δᾱ) on the free variables, δx_ᾱ = δᾱ. */
    cs_status st = cs_design_rest_jvp(o->d, o->q_last, vq, o->nr, o->r, err);
    if (st != CS_OK) return st;
    memcpy(o->dp, o->r, sizeof(double) * (size_t)o->np);
    if ((st = cs_linkage_mixed_jvp(lk, x, o->dp, o->gx, err)) != CS_OK) return st;
    double mixed_alpha = o->gx[o->abar];
    alpha_column(o);
    for (int64_t i = 0; i < o->n; ++i) o->c[i] = -(o->gx[i] + o->hl[i] * v_alpha);
    if ((st = back_solve(o, o->c, o->x, err)) != CS_OK) return st;
    o->x[o->abar] = v_alpha;
    /* Energy: (1/E0) [∂²E/∂p² δp + ∂²E/∂p∂x δx ; ∂²E/∂ᾱ∂p δp + (H δx)_ᾱ]. */
    if ((st = cs_linkage_param_hvp(lk, x, o->dp, o->gp, err)) != CS_OK) return st;
    if ((st = cs_linkage_mixed_vjp(lk, x, o->x, o->gpt, err)) != CS_OK) return st;
    for (int64_t i = 0; i < o->np; ++i) o->gp[i] = (o->gp[i] + o->gpt[i]) / o->E0;
    cs_sparse_matvec(H, o->x, o->hl);
    *h_alpha = (mixed_alpha + o->hl[o->abar]) / o->E0;
    /* Fitting (Gauss–Newton) and the attraction's share: a = (w_T/l0² − ka/E0) ∇²F δx on the joints,
     * pulled back through the equilibrium: −[∂²E/∂p∂x ; H_ᾱ·] H⁻¹ a. */
    double wT = o->def.w_target / (o->l0 * o->l0), c = wT - o->ka / o->E0, f;
    for (int64_t j = 0; j < o->nj; ++j)
        for (int k = 0; k < 3; ++k) o->joints[3 * j + k] = x[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + k];
    double *hb = o->hb;
    memset(hb, 0, sizeof(double) * 9 * (size_t)o->nj);
    if ((st = o->target.eval(o->target.ctx, o->joints, &f, NULL, hb, err)) != CS_OK) return st;
    memset(o->c, 0, sizeof(double) * (size_t)o->n);
    for (int64_t j = 0; j < o->nj; ++j) {
        int64_t v0 = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P;
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) o->c[v0 + a] += c * hb[9 * j + 3 * a + b] * o->x[v0 + b];
    }
    double ha; /* the joint-position vector a has no ᾱ entry: ha = −λᵀ H_fᾱ */
    if ((st = adjoint(o, o->c, o->gp, &ha, err)) != CS_OK) return st;
    *h_alpha += ha;
    /* Design terms' own curvature, then back to q: (∂p/∂q)ᵀ h_p + the map's curvature. */
    memset(hq, 0, sizeof(double) * (size_t)o->nq);
    for (int k = 0; k < o->def.nterms; ++k) {
        const cs_design_term *t = &o->def.terms[k];
        if (!t->hvp) continue;
        memset(o->gqt, 0, sizeof(double) * (size_t)o->nq), memset(o->gpt, 0, sizeof(double) * (size_t)o->np);
        if ((st = t->hvp(t->ctx, o->q_last, o->p_last, vq, o->dp, o->gqt, o->gpt, err)) != CS_OK) return st;
        for (int64_t i = 0; i < o->nq; ++i) hq[i] += t->weight * o->gqt[i];
        for (int64_t i = 0; i < o->np; ++i) o->gp[i] += t->weight * o->gpt[i];
    }
    if ((st = rest_vjp_params(o, o->q_last, o->gp, o->gqt, err)) != CS_OK) return st;
    for (int64_t i = 0; i < o->nq; ++i) hq[i] += o->gqt[i];
    return map_curvature(o, vq, hq, err);
}


/* ---------------------------------------------------------------------------------- */
/* Checkpoints */

const double *cs_design_opt_state(const cs_design_opt *o, int64_t *size) { return cs_linkage_snapshot_data(o->snap, size); }

cs_status cs_design_opt_restart(cs_design_opt *o, const double *state, int64_t size, const double *q, double alpha,
                                cs_design_opt_eval *ev, double *gq, double *g_alpha, cs_error *err)
{
    if (!o || !state || !q) return cs_error_set(err, CS_ERR_INVALID, "design optimization restart: NULL argument");
    cs_status st = cs_design_rest_params(o->d, q, o->nr, o->r, err);
    if (st != CS_OK) return st;
    if ((st = cs_linkage_snapshot_set_data(o->snap, state, size, err)) != CS_OK) return st;
    /* the saved state is the equilibrium for p(q): make it the last good one, then solve there */
    memcpy(o->p_last, o->r, sizeof(double) * (size_t)o->np);
    cs_linkage_snapshot_restore(o->snap, o->lk);
    o->factor_valid = false, o->have_gradient = false;
    return evaluate(o, q, alpha, true, ev, gq, g_alpha, err);
}
