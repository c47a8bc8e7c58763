/* A design optimization run: scaling, the optimizer's problem, history and checkpoints (see
 * include/cshell/design_optimize.h; thesis §3.5, §3.7). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/design_optimize.h"

#define RING 4 /* recent evaluations kept to label the accepted iterate's terms */

cs_design_optimize_def cs_design_optimize_def_default(void)
{
    cs_design_optimize_def d;
    memset(&d, 0, sizeof d);
    d.problem = cs_design_opt_def_default();
    d.optimizer = cs_opt_def_default();
    d.optimizer.max_iterations = 100;
    d.optimizer.ftol_rel = 1e-5;
    d.optimizer.ftol_window = 5;
    d.optimizer.xtol = 1e-6; /* in z: a micrometre on a metre-sized layout */
    d.optimizer.gtol = 1e-6;
    d.optimizer.radius0 = 0.05; /* in z: 5 % of the layout size; larger first steps leave the solvable region */
    d.w_fairness = 1;
    d.w_curvature = 0;
    d.min_angle = true;
    d.hessian_products = true;
    d.angle = cs_min_angle_def_default();
    d.stress_exponent = 8;
    d.alpha_lower = 1 * CS_DEG;
    d.alpha_upper = 179 * CS_DEG;
    return d;
}

/* What one successful evaluation gave (for the history). */
typedef struct evaluation {
    cs_design_opt_eval ev;
    double constraint, min_angle, alpha;
    double stress_constraint; /* 1 − S/(f σ_yield), NAN when off */
} evaluation;

struct cs_design_optimizer {
    cs_design *d;
    cs_design_optimize_def def;
    cs_design_opt *prob;
    cs_fairness *fair;
    cs_curvature_reg_term creg;
    cs_design_term terms[2];
    int64_t nq, nb, nz, nj; /* design variables q; optimized ones (nq, or the symmetry's base); nb + ᾱ */
    const cs_design_symmetry *sym;
    double alpha0;
    double *q0, *scale, *lower, *upper; /* nq; nz; nz; nz */
    double *q, *gq, *hq, *vq, *angles, *zw, *gw; /* scratch: nq ×4, nj, nz ×2 */
    double *zb, *gb; /* scratch: nz each (the unscaled optimized variables, their gradient) */
    double *zlast;  /* the last successful evaluation (nz) */
    bool have_last, last_grad;
    double *zanchor;      /* the accepted iterate (nz): every trial starts from its equilibrium */
    double *anchor;       /* that equilibrium (nanchor numbers of cs_design_opt_state) */
    int64_t nanchor;
    bool have_anchor;
    double *zbest;  /* the best point the optimizer returned (nz) */
    double *zbest_seen, *best_state, best_f; /* the best feasible evaluation so far and its equilibrium */
    bool have_best_state;
    double *ringz;  /* RING × nz */
    evaluation ring[RING];
    int ring_next;
    cs_opt_state *state;
    cs_design_optimize_row *rows;
    int64_t nrows, caprows;
    int64_t evaluations, newton_iterations;
    double seconds_before, t0;
    bool stop_requested;
    cs_design_optimize_stats stats;
};

/* ---------------------------------------------------------------------------------- */
/* Variables */

/* vq = (∂q/∂z) v: unscaled, then through the symmetry (affine: its JVP is the map's linear part). */
static void push(const cs_design_optimizer *o, const double *v, double *vq)
{
    if (!o->sym) {
        for (int64_t i = 0; i < o->nq; ++i) vq[i] = v[i] * o->scale[i];
        return;
    }
    for (int64_t i = 0; i < o->nb; ++i) o->zb[i] = v[i] * o->scale[i];
    cs_design_symmetry_jvp(o->sym, o->zb, vq);
}

/* g = (∂q/∂z)ᵀ gq (first nb entries of g). */
static void pull(const cs_design_optimizer *o, const double *gq, double *g)
{
    const double *gb = gq;
    if (o->sym) cs_design_symmetry_vjp(o->sym, gq, o->gb), gb = o->gb;
    for (int64_t i = 0; i < o->nb; ++i) g[i] = gb[i] * o->scale[i];
}

static void to_design(const cs_design_optimizer *o, const double *z, double *q, double *alpha)
{
    if (o->sym) {
        for (int64_t i = 0; i < o->nb; ++i) o->zb[i] = z[i] * o->scale[i];
        cs_design_symmetry_expand(o->sym, o->zb, q);
    } else {
        push(o, z, q);
    }
    *alpha = o->def.fix_alpha ? o->alpha0 : z[o->nb];
}

static void to_scaled(const cs_design_optimizer *o, const double *q, double alpha, double *z)
{
    const double *b = q;
    if (o->sym) cs_design_symmetry_reduce(o->sym, q, o->zb), b = o->zb;
    for (int64_t i = 0; i < o->nb; ++i) z[i] = b[i] / o->scale[i];
    if (!o->def.fix_alpha) z[o->nb] = alpha;
}

/* Scales of z (design note): L for node coordinates, the initial chord for a segment's offsets. */
static cs_status make_scales(cs_design_optimizer *o, cs_error *err)
{
    int64_t nn = cs_design_nnodes(o->d), k = cs_design_control_points(o->d);
    double L = cs_xy_bounds(nn, o->q0, 2, NULL, NULL);
    if (!(L > 0 && isfinite(L))) return cs_error_set(err, CS_ERR_INVALID, "design optimization: the nodes span no length");
    double *sq = o->hq; /* the scales of q, then those of the optimized variables */
    for (int64_t i = 0; i < 2 * nn; ++i) sq[i] = L;
    for (int64_t s = 0; s < cs_design_nsegments(o->d); ++s) {
        int64_t curve, a, b, first = cs_design_offset_index(o->d, s);
        cs_design_segment(o->d, s, &curve, &a, &b);
        double chord = hypot(o->q0[2 * b] - o->q0[2 * a], o->q0[2 * b + 1] - o->q0[2 * a + 1]);
        for (int64_t i = 0; i < k; ++i) sq[first + i] = chord > 1e-9 * L ? chord : L;
    }
    if (o->sym) { /* base offsets take their first copy's chord; base nodes L (reduce turns vectors) */
        cs_design_symmetry_reduce(o->sym, sq, o->scale);
        for (int64_t i = 0; i < 2 * cs_design_symmetry_nbase_nodes(o->sym); ++i) o->scale[i] = L;
    } else {
        memcpy(o->scale, sq, sizeof(double) * (size_t)o->nq);
    }
    for (int64_t i = 0; i < o->nz; ++i) o->lower[i] = -INFINITY, o->upper[i] = INFINITY;
    if (!o->def.fix_alpha) o->lower[o->nb] = o->def.alpha_lower, o->upper[o->nb] = o->def.alpha_upper;
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* The optimizer's problem */

/* The constraint at q: c and its gradient in q (into gq when not NULL), the smallest angle. */
static cs_status constraint(cs_design_optimizer *o, const double *q, double *c, double *gq, double *amin,
                            cs_error *err)
{
    *c = NAN;
    cs_status st = o->def.min_angle ? cs_min_angle_constraint(o->d, q, &o->def.angle, c, gq, o->angles, err)
                                    : cs_flat_angles(o->d, q, o->angles, err);
    *amin = INFINITY;
    for (int64_t j = 0; st == CS_OK && j < o->nj; ++j) *amin = fmin(*amin, o->angles[j]);
    return st;
}

static bool stress_limited(const cs_design_optimizer *o) { return o->def.max_stress_fraction > 0; }

/* The stress constraint at the problem's last equilibrium, c_σ = 1 − S/(f σ_yield) (design note), and
 * when jac is not NULL its row in z (n_z entries, through the stress's adjoint). */
static cs_status stress_constraint(cs_design_optimizer *o, double *c, double *jac, cs_error *err)
{
    *c = NAN;
    if (!stress_limited(o)) return CS_OK;
    double S, ga, scale = -1 / (o->def.max_stress_fraction * o->def.yield_stress);
    cs_status st = cs_design_opt_stress(o->prob, o->def.stress_materials, o->def.stress_exponent, &S, NULL,
                                        jac ? o->vq : NULL, &ga, err);
    if (st != CS_OK) return st;
    *c = 1 + scale * S;
    if (!jac) return CS_OK;
    for (int64_t i = 0; i < o->nq; ++i) o->vq[i] *= scale;
    pull(o, o->vq, jac);
    if (!o->def.fix_alpha) jac[o->nb] = scale * ga;
    return CS_OK;
}

/* Within every constraint's tolerance. */
static bool feasible(const cs_design_optimizer *o, const evaluation *e)
{
    double tol = -o->def.optimizer.ctol;
    return (!o->def.min_angle || e->constraint >= tol) && (!stress_limited(o) || e->stress_constraint >= tol);
}

/* Everything at z; a design the equilibrium or the spline maps cannot take is a point that cannot be
 * evaluated (CS_NOT_CONVERGED), not an error. */
static bool same(const cs_design_optimizer *o, const double *a, const double *b)
{
    return memcmp(a, b, sizeof(double) * (size_t)o->nz) == 0;
}

/* Make the accepted iterate's equilibrium the problem's last good state again (after rejected trials,
 * or on resuming): the next solve starts from it, and its prediction from its factorization. With ev,
 * this is the evaluation at the iterate (gradient into gq when not NULL). */
static cs_status revert(cs_design_optimizer *o, cs_design_opt_eval *ev, double *gq, double *ga, cs_error *err)
{
    double alpha, g = 0, t = cs_clock_seconds();
    to_design(o, o->zanchor, o->q, &alpha);
    cs_status st = cs_design_opt_restart(o->prob, o->anchor, o->nanchor, o->q, alpha, ev, gq, ga ? ga : &g, err);
    if (st == CS_NOT_CONVERGED) {
        /* the restored equilibrium does not factor as stable (a Hessian whose lowest eigenvalues are
         * round-off small can fall either side): solve from it, and keep what that finds */
        st = cs_design_opt_evaluate(o->prob, o->q, alpha, ev, gq, ga ? ga : &g, err);
        if (st == CS_OK) memcpy(o->anchor, cs_design_opt_state(o->prob, &o->nanchor), sizeof(double) * (size_t)o->nanchor);
    }
    o->stats.seconds_restore += cs_clock_seconds() - t;
    if (st == CS_NOT_CONVERGED) {
        char msg[CS_ERROR_MSG_LEN];
        snprintf(msg, sizeof msg, "%s", err ? err->message : "");
        return cs_error_set(err, CS_ERR_NUMERIC, "design optimization: the equilibrium of the accepted iterate could "
                            "not be solved again (%s)", msg);
    }
    if (st != CS_OK) return st;
    memcpy(o->zlast, o->zanchor, sizeof(double) * (size_t)o->nz);
    o->have_last = true, o->last_grad = gq != NULL;
    return CS_OK;
}

static cs_status evaluate(cs_design_optimizer *o, const double *z, double *f, double *grad, double *c, double *jac,
                          cs_error *err)
{
    double alpha, ga = 0;
    evaluation e;
    cs_status st = CS_OK;
    bool done = false;
    if (o->have_anchor && same(o, z, o->zanchor)) { /* the iterate itself: its equilibrium, exactly */
        done = true;
        st = revert(o, &e.ev, grad ? o->gq : NULL, &ga, err);
    } else if (o->have_anchor && (!o->have_last || !same(o, o->zlast, o->zanchor))) {
        st = revert(o, NULL, NULL, NULL, err);
    }
    if (st != CS_OK) return st;
    to_design(o, z, o->q, &alpha);
    if (!done) st = cs_design_opt_evaluate(o->prob, o->q, alpha, &e.ev, grad ? o->gq : NULL, &ga, err);
    if (st == CS_OK) st = constraint(o, o->q, &e.constraint, jac ? o->hq : NULL, &e.min_angle, err);
    int ks = o->def.min_angle ? 1 : 0; /* the stress constraint's row */
    if (st == CS_OK) st = stress_constraint(o, &e.stress_constraint, jac ? jac + ks * o->nz : NULL, err);
    if (st == CS_ERR_INVALID || st == CS_ERR_NUMERIC) st = CS_NOT_CONVERGED;
    if (st != CS_OK) {
        o->last_grad = false; /* the problem went back to its last good state, without its gradient */
        return st;
    }
    e.alpha = alpha;
    o->evaluations++, o->newton_iterations += e.ev.newton_iterations;
    *f = e.ev.objective;
    if (grad) pull(o, o->gq, grad);
    if (grad && !o->def.fix_alpha) grad[o->nb] = ga;
    if (c && o->def.min_angle) c[0] = e.constraint;
    if (jac && o->def.min_angle) pull(o, o->hq, jac);
    if (jac && o->def.min_angle && !o->def.fix_alpha) jac[o->nb] = 0;
    if (c && stress_limited(o)) c[ks] = e.stress_constraint;
    memcpy(o->zlast, z, sizeof(double) * (size_t)o->nz);
    o->have_last = true, o->last_grad = grad != NULL;
    if (o->best_state && feasible(o, &e) &&
        (!o->have_best_state || e.ev.objective < o->best_f)) { /* keep its equilibrium for the outputs */
        int64_t n;
        const double *x = cs_design_opt_state(o->prob, &n);
        memcpy(o->best_state, x, sizeof(double) * (size_t)n);
        memcpy(o->zbest_seen, z, sizeof(double) * (size_t)o->nz);
        o->best_f = e.ev.objective, o->have_best_state = true;
    }
    memcpy(o->ringz + o->ring_next * o->nz, z, sizeof(double) * (size_t)o->nz);
    o->ring[o->ring_next] = e;
    o->ring_next = (o->ring_next + 1) % RING;
    return CS_OK;
}

static cs_status problem_eval(void *ctx, const double *z, double *f, double *grad, double *c, double *jac,
                              cs_error *err)
{
    cs_design_optimizer *o = ctx;
    double t = cs_clock_seconds();
    cs_status st = evaluate(o, z, f, grad, c, jac, err);
    t = cs_clock_seconds() - t;
    o->stats.seconds_eval += t;
    if (st == CS_OK) o->stats.gradients += grad != NULL;
    if (st == CS_NOT_CONVERGED) o->stats.failed++, o->stats.seconds_failed += t;
    return st;
}

/* ∇²J v in z: the problem's product needs its gradient at z, so evaluate there again when the last
 * evaluation was elsewhere. */
static cs_status problem_hvp(void *ctx, const double *z, const double *v, double *out, cs_error *err)
{
    cs_design_optimizer *o = ctx;
    double t = cs_clock_seconds();
    o->stats.hvps++;
    if (!o->have_last || !o->last_grad || memcmp(z, o->zlast, sizeof(double) * (size_t)o->nz) != 0) {
        double f;
        cs_status st = evaluate(o, z, &f, o->gw, NULL, NULL, err);
        if (st != CS_OK)
            return st == CS_NOT_CONVERGED ? cs_error_set(err, CS_ERR_NUMERIC, "design optimization: the equilibrium "
                                                         "at an accepted iterate could not be solved again")
                                          : st;
    }
    push(o, v, o->vq);
    double ha = 0;
    cs_status st = cs_design_opt_hvp(o->prob, o->vq, o->def.fix_alpha ? 0 : v[o->nb], o->hq, &ha, err);
    if (st != CS_OK) return st;
    pull(o, o->hq, out);
    if (!o->def.fix_alpha) out[o->nb] = ha;
    o->stats.seconds_hvp += cs_clock_seconds() - t;
    return CS_OK;
}

static double elapsed(const cs_design_optimizer *o) { return o->seconds_before + cs_clock_seconds() - o->t0; }

/* Append a history row for evaluation e at iteration it. */
static bool add_row(cs_design_optimizer *o, int64_t it, const evaluation *e, double step)
{
    if (o->nrows == o->caprows) {
        int64_t cap = o->caprows ? 2 * o->caprows : 64;
        cs_design_optimize_row *r = cs_realloc(o->rows, sizeof *r * (size_t)cap);
        if (!r) return false;
        o->rows = r, o->caprows = cap;
    }
    cs_design_optimize_row *r = &o->rows[o->nrows++];
    r->iteration = it;
    r->objective = e->ev.objective, r->energy_term = e->ev.energy_term, r->target_term = e->ev.target_term;
    r->regularization = e->ev.regularization, r->energy = e->ev.energy;
    r->constraint = o->def.min_angle ? e->constraint : NAN;
    r->min_angle = e->min_angle, r->alpha = e->alpha, r->step = step;
    r->evaluations = o->evaluations, r->newton_iterations = o->newton_iterations, r->seconds = elapsed(o);
    return true;
}

/* The problem's last good state (at zlast) becomes the anchor. */
static void set_anchor(cs_design_optimizer *o)
{
    int64_t n;
    const double *x = cs_design_opt_state(o->prob, &n);
    CS_ASSERT(n == o->nanchor);
    memcpy(o->anchor, x, sizeof(double) * (size_t)n);
    memcpy(o->zanchor, o->zlast, sizeof(double) * (size_t)o->nz);
    o->have_anchor = true;
}

static bool problem_iteration(void *ctx, const cs_opt_iteration *it)
{
    cs_design_optimizer *o = ctx;
    if (o->have_last && same(o, o->zlast, it->z)) { /* a step accepted at the last point */
        set_anchor(o);
        /* the next evaluation restores it and factors its Hessian there (revert), exactly as a run
         * resumed from this iterate's checkpoint does, so that both go on bitwise alike (the solve's
         * own last factorization was one Newton step before its final state) */
        o->have_last = false;
    }
    const evaluation *e = NULL;
    for (int k = 0; k < RING && !e; ++k)
        if (memcmp(o->ringz + k * o->nz, it->z, sizeof(double) * (size_t)o->nz) == 0) e = &o->ring[k];
    evaluation none = {.ev = {.objective = it->f, .energy_term = NAN, .target_term = NAN, .regularization = NAN,
                              .energy = NAN},
                       .constraint = it->c && o->def.min_angle ? it->c[0] : NAN, .min_angle = NAN, .alpha = NAN};
    if (!add_row(o, it->iteration, e ? e : &none, it->step_norm)) return false; /* out of memory: stop cleanly */
    if (o->def.on_iteration && !o->def.on_iteration(o->def.ctx, &o->rows[o->nrows - 1])) o->stop_requested = true;
    return !o->stop_requested;
}

static cs_opt_problem make_problem(cs_design_optimizer *o)
{
    cs_opt_problem p = {.n = o->nz, .m = (o->def.min_angle ? 1 : 0) + (stress_limited(o) ? 1 : 0),
                        .lower = o->lower, .upper = o->upper, .ctx = o, .eval = problem_eval,
                        .hvp = o->def.hessian_products ? problem_hvp : NULL, .on_iteration = problem_iteration};
    return p;
}

/* ---------------------------------------------------------------------------------- */
/* Lifetime */

static cs_status alloc_all(cs_design_optimizer *o, cs_error *err)
{
    size_t nq = (size_t)o->nq, nz = (size_t)o->nz, nj = (size_t)o->nj;
    o->q0 = cs_malloc(sizeof(double) * (5 * nq + nj + (12 + RING) * nz));
    if (!o->q0) return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
    o->q = o->q0 + nq, o->gq = o->q + nq, o->hq = o->gq + nq, o->vq = o->hq + nq, o->angles = o->vq + nq;
    o->scale = o->angles + nj, o->lower = o->scale + nz, o->upper = o->lower + nz, o->zw = o->upper + nz;
    o->gw = o->zw + nz, o->zlast = o->gw + nz, o->zbest = o->zlast + nz, o->ringz = o->zbest + nz;
    o->zanchor = o->ringz + RING * nz, o->zbest_seen = o->zanchor + nz, o->zb = o->zbest_seen + nz, o->gb = o->zb + nz;
    return CS_OK;
}

/* q0, made exactly symmetric (Q(reduce(q0))) when the run keeps a symmetry: a file's coordinates
 * carry it to its printed digits only. */
static cs_status start_design(cs_design_optimizer *o, const double *q0, cs_error *err)
{
    memcpy(o->q0, q0, sizeof(double) * (size_t)o->nq);
    if (!o->sym) return CS_OK;
    double off = cs_design_symmetry_project(o->sym, q0, o->zb, o->q0), size = 0;
    for (int64_t i = 0; i < o->nq; ++i) size = fmax(size, fabs(q0[i]));
    if (!(off <= 1e-6 * size))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: the start design is not symmetric (a variable "
                            "is %.3g m off its symmetric copy)", off);
    return CS_OK;
}

static cs_status check_def(const cs_design_optimize_def *d, double alpha, cs_error *err)
{
    if (!(d->w_fairness >= 0 && isfinite(d->w_fairness)) || !(d->w_curvature >= 0 && isfinite(d->w_curvature)))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: regularization weights must be finite and >= 0");
    if (!(d->alpha_lower > 0 && d->alpha_lower < d->alpha_upper && d->alpha_upper < CS_PI))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: angle bounds must satisfy 0 < lower < upper < pi");
    if (!d->fix_alpha && !(alpha >= d->alpha_lower && alpha <= d->alpha_upper))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: the deployed angle %.6g deg is outside its "
                            "bounds [%.6g, %.6g] deg", alpha / CS_DEG, d->alpha_lower / CS_DEG, d->alpha_upper / CS_DEG);
    if (d->problem.nterms != 0)
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: the run sets the problem's terms itself");
    return CS_OK;
}

/* The stress constraint's options, when it is on: its materials for every segment of lk. */
static cs_status check_stress_def(const cs_design_optimize_def *d, const cs_linkage *lk, cs_error *err)
{
    if (!(d->max_stress_fraction >= 0 && isfinite(d->max_stress_fraction)))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: the stress fraction must be finite and >= 0");
    if (d->max_stress_fraction == 0) return CS_OK;
    if (!(d->yield_stress > 0 && isfinite(d->yield_stress)))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: the stress constraint needs a yield stress > 0");
    if (!(d->stress_exponent >= 1 && isfinite(d->stress_exponent)))
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: the stress exponent must be finite and >= 1");
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        const cs_stress_material *m = d->stress_materials ? &d->stress_materials[s] : NULL;
        if (!m || !m->section || !(m->youngs > 0 && isfinite(m->youngs)) || !(m->shear > 0 && isfinite(m->shear)))
            return cs_error_set(err, CS_ERR_INVALID, "design optimization: the stress constraint needs a section and "
                                "finite E, G > 0 for every segment (segment %lld)", (long long)s);
    }
    return CS_OK;
}

/* The regularizers as design terms (R_ip with l0 = L, R_κ with κ̄0 at q0). */
static cs_status make_terms(cs_design_optimizer *o, cs_linkage *lk, cs_error *err)
{
    int nt = 0;
    if (o->def.w_fairness > 0) {
        cs_fairness_def fd = cs_fairness_def_default();
        fd.l0 = o->scale[0], fd.q_ref = o->q0;
        if (!(o->fair = cs_fairness_create(o->d, &fd, err))) return err ? err->status : CS_ERR_NOMEM;
        o->terms[nt++] = cs_fairness_design_term(o->fair, o->def.w_fairness);
    }
    if (o->def.w_curvature > 0) {
        int64_t np = cs_linkage_nparams(lk);
        double *p = cs_malloc(sizeof(double) * (size_t)np);
        if (!p) return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
        cs_linkage_params_get(lk, p);
        cs_status st = cs_curvature_reg_scale(o->d, p, np, &o->creg.kappa0, err);
        cs_free(p);
        if (st != CS_OK) return st;
        o->creg.design = o->d;
        o->terms[nt++] = cs_curvature_reg_design_term(&o->creg, o->def.w_curvature);
    }
    o->def.problem.nterms = nt, o->def.problem.terms = o->terms;
    return CS_OK;
}

cs_design_optimizer *cs_design_optimizer_create(cs_design *d, const double *q0, cs_linkage *lk, double alpha,
                                                const cs_joint_potential *target, const cs_design_optimize_def *def,
                                                cs_error *err)
{
    cs_design_optimize_def df = def ? *def : cs_design_optimize_def_default();
    if (!d || !q0 || !lk || !target) {
        cs_error_set(err, CS_ERR_INVALID, "design optimization: NULL design, q0, linkage or target");
        return NULL;
    }
    if (check_def(&df, alpha, err) != CS_OK || check_stress_def(&df, lk, err) != CS_OK) return NULL;
    cs_design_optimizer *o = cs_calloc(1, sizeof *o);
    if (!o) {
        cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
        return NULL;
    }
    o->d = d, o->def = df, o->alpha0 = alpha, o->t0 = cs_clock_seconds();
    o->sym = df.symmetry;
    o->nq = cs_design_nvars(d), o->nb = o->sym ? cs_design_symmetry_nvars(o->sym) : o->nq;
    o->nz = o->nb + (df.fix_alpha ? 0 : 1), o->nj = cs_design_njoints(d);
    cs_status st = alloc_all(o, err);
    if (st == CS_OK) st = start_design(o, q0, err);
    if (st == CS_OK) st = make_scales(o, err);
    if (st == CS_OK) st = make_terms(o, lk, err);
    if (st == CS_OK && !(o->prob = cs_design_opt_create(d, o->q0, lk, alpha, target, &o->def.problem, err)))
        st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK) {
        /* row 0: the start, with its constraint (an infeasible start is the optimizer's to repair) */
        double f, c[2];
        to_scaled(o, o->q0, alpha, o->zw);
        st = evaluate(o, o->zw, &f, NULL, c, NULL, err);
        if (st == CS_NOT_CONVERGED)
            st = cs_error_set(err, CS_NOT_CONVERGED, "design optimization: the start design cannot be evaluated "
                              "(its flat opening angles, its equilibrium, or a segment shorter than "
                              "twice a stacking offset)");
        if (st == CS_OK && !add_row(o, 0, &o->ring[(o->ring_next + RING - 1) % RING], 0))
            st = cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
        cs_design_opt_state(o->prob, &o->nanchor);
        if (st == CS_OK && (!(o->anchor = cs_malloc(sizeof(double) * (size_t)o->nanchor)) ||
                            !(o->best_state = cs_malloc(sizeof(double) * (size_t)o->nanchor))))
            st = cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory");
        if (st == CS_OK) set_anchor(o);
        memcpy(o->zbest, o->zw, sizeof(double) * (size_t)o->nz);
    }
    if (st != CS_OK) cs_design_optimizer_destroy(&o);
    return o;
}

void cs_design_optimizer_destroy(cs_design_optimizer **op)
{
    if (!op || !*op) return;
    cs_design_optimizer *o = *op;
    cs_opt_state_destroy(&o->state);
    cs_design_opt_destroy(&o->prob);
    cs_fairness_destroy(&o->fair);
    cs_free(o->rows);
    cs_free(o->anchor);
    cs_free(o->best_state);
    cs_free(o->q0);
    cs_free(o);
    *op = NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Running */

/* Newton–CG one iteration per call of its state, so that the run can be saved between any two. */
static cs_status run_newton_cg(cs_design_optimizer *o, const cs_opt_problem *p, cs_opt_report *rep, cs_error *err)
{
    cs_status st = CS_OK;
    if (!o->state && (st = cs_opt_state_create(p, &o->def.optimizer, o->zbest, &o->state, err)) != CS_OK) return st;
    double t_start = cs_clock_seconds();
    cs_opt_def one = o->def.optimizer;
    one.time_limit = 0;
    for (;;) {
        int64_t done = cs_opt_state_iterations(o->state);
        one.max_iterations = done + 1 < o->def.optimizer.max_iterations ? done + 1 : o->def.optimizer.max_iterations;
        st = cs_opt_state_run(o->state, p, &one, o->zw, rep, err);
        if (rep->status == CS_OPT_ERROR || st < 0) return st;
        memcpy(o->zbest, o->zw, sizeof(double) * (size_t)o->nz);
        if (rep->status != CS_OPT_MAX_ITERATIONS || rep->iterations >= o->def.optimizer.max_iterations) return st;
        double limit = o->def.optimizer.time_limit;
        if (limit > 0 && cs_clock_seconds() - t_start >= limit) {
            rep->status = CS_OPT_TIME_LIMIT;
            snprintf(rep->message, sizeof rep->message, "time_limit (%g s) reached", limit);
            return CS_NOT_CONVERGED;
        }
    }
}

cs_status cs_design_optimizer_run(cs_design_optimizer *o, cs_opt_report *rep, cs_error *err)
{
    if (!o || !rep) return cs_error_set(err, CS_ERR_INVALID, "design optimization: NULL argument");
    o->stop_requested = false;
    cs_opt_problem p = make_problem(o);
    cs_status st;
    if (o->def.optimizer.method == CS_OPT_NEWTON_CG) {
        st = run_newton_cg(o, &p, rep, err);
    } else {
        memcpy(o->zw, o->zbest, sizeof(double) * (size_t)o->nz);
        st = cs_opt_minimize(&p, &o->def.optimizer, o->zw, rep, err);
        if (rep->status != CS_OPT_ERROR) memcpy(o->zbest, o->zw, sizeof(double) * (size_t)o->nz);
    }
    rep->seconds = elapsed(o);
    return st;
}

const double *cs_design_optimizer_best_q(const cs_design_optimizer *o)
{
    double alpha;
    to_design(o, o->zbest, o->q, &alpha);
    return o->q;
}

double cs_design_optimizer_best_alpha(const cs_design_optimizer *o)
{
    return o->def.fix_alpha ? o->alpha0 : o->zbest[o->nb];
}

cs_status cs_design_optimizer_settle(cs_design_optimizer *o, cs_design_opt_eval *ev, cs_error *err)
{
    double f;
    cs_status st;
    if (o->have_best_state && same(o, o->zbest, o->zbest_seen)) {
        /* the best point's own equilibrium, restored exactly (solving again from elsewhere may fail) */
        memcpy(o->anchor, o->best_state, sizeof(double) * (size_t)o->nanchor);
        memcpy(o->zanchor, o->zbest, sizeof(double) * (size_t)o->nz);
        o->have_anchor = true, o->have_last = false;
    }
    st = evaluate(o, o->zbest, &f, NULL, NULL, NULL, err);
    if (st == CS_NOT_CONVERGED)
        return cs_error_set(err, CS_NOT_CONVERGED, "design optimization: the best design's equilibrium could not be "
                            "solved again");
    if (st == CS_OK && ev) *ev = o->ring[(o->ring_next + RING - 1) % RING].ev;
    return st;
}

const cs_design_optimize_row *cs_design_optimizer_history(const cs_design_optimizer *o, int64_t *count)
{
    *count = o->nrows;
    return o->rows;
}

cs_design_opt *cs_design_optimizer_problem(const cs_design_optimizer *o) { return o->prob; }

cs_design_optimize_stats cs_design_optimizer_stats(const cs_design_optimizer *o)
{
    cs_design_optimize_stats s = o->stats;
    s.evaluations = o->evaluations;
    return s;
}

/* ---------------------------------------------------------------------------------- */
/* Checkpoints: "CSDOPT01", then little-endian int64 and IEEE doubles (a byte copy on the
 * little-endian machines this builds for; the Newton–CG state is itself versioned). */

static const char MAGIC[8] = {'C', 'S', 'D', 'O', 'P', 'T', '0', '1'};
#define ROW_FIELDS 13

typedef struct wbuf {
    unsigned char *p;
    size_t n, cap;
    bool failed;
} wbuf;

static void put(wbuf *b, const void *data, size_t n)
{
    if (b->failed) return;
    if (b->n + n > b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 4096;
        while (cap < b->n + n) cap *= 2;
        unsigned char *q = cs_realloc(b->p, cap);
        if (!q) {
            b->failed = true;
            return;
        }
        b->p = q, b->cap = cap;
    }
    memcpy(b->p + b->n, data, n);
    b->n += n;
}

static void put_i64(wbuf *b, int64_t v) { put(b, &v, sizeof v); }
static void put_f64(wbuf *b, double v) { put(b, &v, sizeof v); }

static void row_pack(const cs_design_optimize_row *r, double *v)
{
    const double f[ROW_FIELDS] = {(double)r->iteration, r->objective, r->energy_term, r->target_term,
                                  r->regularization, r->energy, r->constraint, r->min_angle, r->alpha, r->step,
                                  (double)r->evaluations, (double)r->newton_iterations, r->seconds};
    memcpy(v, f, sizeof f);
}

static void row_unpack(const double *v, cs_design_optimize_row *r)
{
    *r = (cs_design_optimize_row){(int64_t)v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9],
                                  (int64_t)v[10], (int64_t)v[11], v[12]};
}

cs_status cs_design_optimizer_save(const cs_design_optimizer *o, unsigned char **buf, size_t *size, cs_error *err)
{
    if (!o || !buf || !size) return cs_error_set(err, CS_ERR_INVALID, "design optimization: NULL argument");
    if (o->def.optimizer.method != CS_OPT_NEWTON_CG)
        return cs_error_set(err, CS_ERR_INVALID, "design optimization: only a Newton-CG run can be saved (this one "
                            "uses %s)", cs_opt_method_name(o->def.optimizer.method));
    unsigned char *sb = NULL;
    size_t ssize = 0;
    cs_status st = o->state ? cs_opt_state_save(o->state, &sb, &ssize, err) : CS_OK;
    if (st != CS_OK) return st;
    wbuf b = {0};
    put(&b, MAGIC, sizeof MAGIC);
    put_i64(&b, o->nq), put_i64(&b, o->nz), put_i64(&b, o->nanchor), put_i64(&b, o->nrows), put_i64(&b, (int64_t)ssize);
    put(&b, o->q0, sizeof(double) * (size_t)o->nq);
    put_f64(&b, o->alpha0);
    put(&b, o->zanchor, sizeof(double) * (size_t)o->nz);
    put(&b, o->anchor, sizeof(double) * (size_t)o->nanchor);
    put(&b, o->zbest, sizeof(double) * (size_t)o->nz);
    put_i64(&b, o->evaluations), put_i64(&b, o->newton_iterations);
    put_f64(&b, elapsed(o));
    for (int64_t i = 0; i < o->nrows; ++i) {
        double v[ROW_FIELDS];
        row_pack(&o->rows[i], v);
        put(&b, v, sizeof v);
    }
    if (ssize) put(&b, sb, ssize);
    cs_free(sb);
    if (b.failed) {
        cs_free(b.p);
        return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory for a checkpoint");
    }
    *buf = b.p, *size = b.n;
    return CS_OK;
}

typedef struct rbuf {
    const unsigned char *p;
    size_t n, at;
} rbuf;

static bool get(rbuf *b, void *out, size_t n)
{
    if (b->n - b->at < n) return false;
    memcpy(out, b->p + b->at, n);
    b->at += n;
    return true;
}

static bool get_i64(rbuf *b, int64_t *v) { return get(b, v, sizeof *v); }

/* The fixed-size header: sizes, and that the saved run is this problem's. */
static cs_status load_header(cs_design_optimizer *o, rbuf *b, int64_t *nsnap, int64_t *nrows, int64_t *ssize,
                             cs_error *err)
{
    char magic[8];
    int64_t nq, nz;
    if (!get(b, magic, 8) || memcmp(magic, MAGIC, 8) != 0)
        return cs_error_set(err, CS_ERR_PARSE, "checkpoint: not a design optimization checkpoint (CSDOPT01)");
    if (!get_i64(b, &nq) || !get_i64(b, &nz) || !get_i64(b, nsnap) || !get_i64(b, nrows) || !get_i64(b, ssize))
        return cs_error_set(err, CS_ERR_PARSE, "checkpoint: truncated header");
    if (nq != o->nq || nz != o->nz)
        return cs_error_set(err, CS_ERR_INVALID, "checkpoint: saved for %lld design variables (%s angle), this run has "
                            "%lld (%s)", (long long)nq, nz > nq ? "free" : "fixed", (long long)o->nq,
                            o->nz > o->nq ? "free" : "fixed");
    size_t rest = b->n - b->at, need = sizeof(double) * (size_t)(nq + 2 + 2 * nz) + 2 * sizeof(int64_t);
    if (*nsnap < 0 || *nrows < 0 || *ssize < 0 || (uint64_t)*nsnap > rest / sizeof(double) ||
        (uint64_t)*nrows > rest / (ROW_FIELDS * sizeof(double)) || (uint64_t)*ssize > rest ||
        need + sizeof(double) * (size_t)(*nsnap + ROW_FIELDS * *nrows) + (size_t)*ssize != rest)
        return cs_error_set(err, CS_ERR_PARSE, "checkpoint: sizes do not match its length (damaged file)");
    double alpha0;
    if (!get(b, o->zw, sizeof(double) * (size_t)nq) || !get(b, &alpha0, sizeof alpha0))
        return cs_error_set(err, CS_ERR_PARSE, "checkpoint: truncated");
    if (memcmp(o->zw, o->q0, sizeof(double) * (size_t)nq) != 0 || memcmp(&alpha0, &o->alpha0, sizeof alpha0) != 0)
        return cs_error_set(err, CS_ERR_INVALID, "checkpoint: saved from another start design or deployed angle");
    return CS_OK;
}

cs_status cs_design_optimizer_load(cs_design_optimizer *o, const unsigned char *buf, size_t size, cs_error *err)
{
    if (!o || !buf) return cs_error_set(err, CS_ERR_INVALID, "design optimization: NULL argument");
    rbuf b = {buf, size, 0};
    int64_t nsnap = 0, nrows = 0, ssize = 0, counts[2] = {0};
    cs_status st = load_header(o, &b, &nsnap, &nrows, &ssize, err);
    if (st != CS_OK) return st;
    if (nsnap != o->nanchor)
        return cs_error_set(err, CS_ERR_INVALID, "checkpoint: saved from another linkage (%lld state numbers, this "
                            "one has %lld)", (long long)nsnap, (long long)o->nanchor);
    double secs;
    cs_design_optimize_row *rows = cs_malloc(sizeof *rows * (size_t)(nrows ? nrows : 1));
    if (!rows) return cs_error_set(err, CS_ERR_NOMEM, "design optimization: out of memory reading a checkpoint");
    bool ok = get(&b, o->zanchor, sizeof(double) * (size_t)o->nz) &&
              get(&b, o->anchor, sizeof(double) * (size_t)nsnap) && get(&b, o->zbest, sizeof(double) * (size_t)o->nz) &&
              get_i64(&b, &counts[0]) && get_i64(&b, &counts[1]) && get(&b, &secs, sizeof secs);
    for (int64_t i = 0; ok && i < nrows; ++i) {
        double v[ROW_FIELDS];
        ok = get(&b, v, sizeof v);
        row_unpack(v, &rows[i]);
    }
    cs_opt_state *state = NULL;
    if (!ok) st = cs_error_set(err, CS_ERR_PARSE, "checkpoint: truncated");
    else if (ssize) st = cs_opt_state_load(b.p + b.at, (size_t)ssize, &state, err);
    if (st == CS_OK && (nrows < 1 || (state && cs_opt_state_iterations(state) != rows[nrows - 1].iteration)))
        st = cs_error_set(err, CS_ERR_PARSE, "checkpoint: its history does not match its optimizer state");
    /* the accepted iterate's equilibrium, with its gradient (the next Hessian-vector product is there) */
    if (st == CS_OK) {
        o->have_anchor = true, o->have_last = false;
        st = revert(o, NULL, o->gq, NULL, err);
        if (st != CS_OK) o->have_anchor = false;
    }
    if (st == CS_OK) {
        cs_opt_state_destroy(&o->state);
        o->state = state, state = NULL;
        cs_free(o->rows);
        o->rows = rows, rows = NULL, o->nrows = o->caprows = nrows;
        o->evaluations = counts[0], o->newton_iterations = counts[1];
        o->seconds_before = secs, o->t0 = cs_clock_seconds();
        memset(o->ringz, 0, sizeof(double) * RING * (size_t)o->nz);
    }
    cs_opt_state_destroy(&state);
    cs_free(rows);
    return st;
}
