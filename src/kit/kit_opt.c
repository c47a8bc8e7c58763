/* Kit optimization (thesis §5.7, eq. 5.10–5.13, Appendix B.1–B.2; cshell/kit.h design note,
 * docs/kit.md): the design preservation energy of a rationalized design through its rest and
 * deployed equilibria with its adjoint gradient, and the two stages over the element parameters q̃
 * and over the parts. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/kit.h"
#include "cshell/linkage_modes.h"
#include "kit_internal.h"

cs_kit_preserve_def cs_kit_preserve_def_default(void)
{
    cs_kit_preserve_def d;
    d.w_target = 1e4;
    d.deploy = cs_deploy_def_default();
    return d;
}

struct cs_kit_preserve {
    cs_kit_rational *r;
    cs_linkage *lk;
    cs_kit_preserve_def def;
    cs_newton *newton;
    /* warm starts: the equilibria every evaluation starts from (the last successful evaluation's
     * while following, else those last accepted), the last successful evaluation's, and the rest
     * equilibrium of an evaluation in progress */
    cs_linkage_snapshot *warm_r, *warm_d, *last_r, *last_d, *trial_r, *cont_r, *cont_d;
    /* following a buckled branch: the saddle, the side kept so far, the lowest mode there */
    cs_linkage_snapshot *saddle, *side;
    cs_linkage_modes *modes;
    bool follow;
    int64_t n, np, nv, nj;
    double E0, l0;
    double *target, *q_warm, *q_last, *q_step, *x, *gx, *lam, *gp, *tmp, *mode, *qc;
    int64_t switches; /* branch switches so far (cs_kit_preserve_branch_switches) */
    int64_t solves;       /* equilibrium solves so far (cs_kit_preserve_solve_stats) */
    double solve_seconds; /* their wall time */
};

/* Diagonal of the bounding box of nj points. */
static double box_diagonal(const double *x, int64_t nj)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, s = 0;
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 3; ++c) lo[c] = fmin(lo[c], x[3 * j + c]), hi[c] = fmax(hi[c], x[3 * j + c]);
    for (int c = 0; c < 3; ++c) s += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return sqrt(s);
}

/* Newton from x (fixed entries kept), the linkage left at the solution; a status below CS_OK is an
 * error, CS_OK with rep->status the solve's outcome. */
static cs_status newton_from(cs_kit_preserve *pv, double *x, cs_newton_report *rep, int *iterations, cs_error *err)
{
    memset(rep, 0, sizeof *rep);
    cs_status st = cs_newton_solve(pv->newton, x, rep, err);
    pv->solves++, pv->solve_seconds += rep->seconds_total;
    if (iterations) *iterations += rep->iterations;
    if (st < CS_OK) return st;
    if (st == CS_OK) st = cs_linkage_set_state(pv->lk, x, err);
    if (st > CS_OK && rep->status == CS_OK) rep->status = st;
    return st < CS_OK ? st : CS_OK;
}

/* Branch switches from one saddle: one per negative eigenvalue that a pushed side still has. */
#define MAX_SWITCHES 4
/* Relative energy difference below which the two sides of a switch tie (the +v side is kept). */
#define SIDE_TIE 1e-9

/* One branch switch from the converged saddle the linkage is at (the solver's Hessian there): the
 * lowest mode v of the reduced Hessian (cshell/linkage_modes.h), a push along ±v by
 * cs_linkage_branch_amplitude (docs/equations.md "Modes and branch switching", as deployment's
 * branch switching), Newton from each side, the linkage left at the converged side of lower energy,
 * stable ones first. Both sides are tried and the eigen-solver's start vector is fixed, so the
 * choice does not depend on the process or thread that evaluates the design. *switched false (the
 * linkage at the saddle) when the Hessian has no negative eigenvalue or neither side converges. */
static cs_status switch_branch(cs_kit_preserve *pv, int *iterations, bool *switched, bool *stable, cs_error *err)
{
    *switched = false;
    if (!pv->modes && !(pv->modes = cs_linkage_modes_create(pv->lk, NULL, err))) return err ? err->status : CS_ERR_NOMEM;
    double lam = NAN;
    cs_error e;
    cs_status st = cs_linkage_modes_lowest(pv->modes, pv->lk, cs_newton_hessian(pv->newton), 1, &lam, pv->mode, NULL, &e);
    if (st == CS_ERR_NOMEM) return cs_error_set(err, st, "kit: %s", e.message);
    if (st != CS_OK || !(lam < 0)) return CS_OK;
    size_t n = (size_t)pv->n;
    cs_linkage_snapshot_save(pv->saddle, pv->lk);
    memcpy(pv->qc, cs_linkage_state(pv->lk), sizeof(double) * n);
    double a = cs_linkage_branch_amplitude(pv->lk, pv->qc, pv->mode, pv->l0, pv->x), best = INFINITY;
    /* A pitchfork just past its critical load buckles by micrometres: the forces that tell the buckled
     * branch from the saddle lie below the equilibria's absolute tolerance, so the sides are solved to
     * a thousandth of it, their negative-curvature steps towards their side, with as many iterations
     * as deployment's correctors (a side may have far to walk). */
    cs_newton_def d0 = cs_newton_get_def(pv->newton), ds = d0;
    ds.gtol_abs *= 1e-3, ds.energy_tol = 0, ds.max_iter = d0.max_iter > 1000 ? d0.max_iter : 1000, ds.escape_hint = pv->mode;
    if ((st = cs_newton_set_def(pv->newton, &ds, err)) != CS_OK) return st;
    bool best_stable = false;
    for (int side = 0; side < 2 && st == CS_OK; ++side) {
        if (side) /* the other side: −v, also as the escape hint */
            for (size_t i = 0; i < n; ++i) pv->mode[i] = -pv->mode[i];
        cs_linkage_snapshot_restore(pv->saddle, pv->lk);
        cs_linkage_line_point(pv->lk, pv->qc, pv->mode, a, pv->x);
        cs_newton_report rep;
        if ((st = newton_from(pv, pv->x, &rep, iterations, err)) != CS_OK || rep.status != CS_OK) continue;
        double E = cs_linkage_energy(pv->lk, cs_linkage_state(pv->lk), NULL);
        bool lower = *switched ? E < best - SIDE_TIE * fabs(best) : isfinite(E);
        if (isfinite(E) && (rep.stable > best_stable || (rep.stable == best_stable && lower))) {
            cs_linkage_snapshot_save(pv->side, pv->lk);
            best = E, best_stable = rep.stable, *switched = true;
        }
    }
    cs_status sd = cs_newton_set_def(pv->newton, &d0, err);
    if (st != CS_OK || (st = sd) != CS_OK) return st;
    cs_linkage_snapshot_restore(*switched ? pv->side : pv->saddle, pv->lk);
    if (*switched) pv->switches++;
    /* the solver's factorization at the kept state (the adjoint's back-solves use it) */
    memcpy(pv->x, cs_linkage_state(pv->lk), sizeof(double) * n);
    cs_newton_report rep;
    memset(&rep, 0, sizeof rep);
    st = cs_newton_factor_at(pv->newton, pv->x, &rep, err);
    *stable = rep.stable;
    return st;
}

/* Newton from the linkage's state (fixed entries kept); the linkage is left at the solution. A
 * converged saddle (e.g. a flat assembly that its pre-stress buckles) is followed onto the stable
 * branch beside it (switch_branch), whose adjoint is as exact as any stable equilibrium's; a solve
 * that does not converge, or a saddle without a stable neighbour, cannot be evaluated. */
static cs_status equilibrium(cs_kit_preserve *pv, const char *which, int *iterations, cs_error *err)
{
    memcpy(pv->x, cs_linkage_state(pv->lk), sizeof(double) * (size_t)pv->n);
    cs_newton_report rep;
    int its = 0;
    cs_status st = newton_from(pv, pv->x, &rep, &its, err);
    bool stable = rep.stable, switched = true;
    for (int k = 0; st == CS_OK && rep.status == CS_OK && !stable && switched && k < MAX_SWITCHES; ++k)
        st = switch_branch(pv, &its, &switched, &stable, err);
    if (iterations) *iterations += its;
    if (st != CS_OK) return st;
    if (rep.status != CS_OK || !stable)
        return cs_error_set(err, CS_NOT_CONVERGED, "kit: %s equilibrium %s after %d iterations", which,
                            rep.status != CS_OK ? cs_status_name(rep.status) : "unstable", its);
    return CS_OK;
}

cs_kit_preserve *cs_kit_preserve_create(cs_kit_rational *r, const double *target, const cs_kit_preserve_def *def,
                                        cs_error *err)
{
    CS_ASSERT(r && target && def);
    if (!(def->w_target >= 0) || !isfinite(def->w_target) || !(def->deploy.target_angle > 0) ||
        !(def->deploy.target_angle < CS_PI)) {
        cs_error_set(err, CS_ERR_INVALID, "kit: preservation energy: w_target must be >= 0 and the deployed angle "
                                          "in (0, pi)");
        return NULL;
    }
    cs_kit_preserve *pv = cs_calloc(1, sizeof *pv);
    if (!pv) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    pv->r = r, pv->lk = cs_kit_rational_linkage(r), pv->def = *def, pv->follow = true;
    pv->n = cs_linkage_nvars(pv->lk), pv->np = cs_linkage_nparams(pv->lk), pv->nv = cs_kit_rational_nvars(r);
    pv->nj = cs_linkage_njoints(pv->lk);
    size_t n = (size_t)pv->n, np = (size_t)pv->np;
    pv->target = cs_malloc(sizeof(double) * (3 * (size_t)pv->nj + 3 * (size_t)pv->nv + 6 * n + 2 * np + 1));
    cs_status st = pv->target ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (st == CS_OK) {
        pv->q_warm = pv->target + 3 * pv->nj, pv->q_last = pv->q_warm + pv->nv, pv->q_step = pv->q_last + pv->nv,
        pv->x = pv->q_step + pv->nv, pv->gx = pv->x + n, pv->lam = pv->gx + n;
        pv->tmp = pv->lam + n, pv->gp = pv->tmp + n + np, pv->mode = pv->gp + np, pv->qc = pv->mode + n;
        memcpy(pv->target, target, sizeof(double) * 3 * (size_t)pv->nj);
        memcpy(pv->q_last, cs_kit_rational_q0(r), sizeof(double) * (size_t)pv->nv);
        memcpy(pv->q_warm, pv->q_last, sizeof(double) * (size_t)pv->nv);
        pv->l0 = box_diagonal(target, pv->nj);
        if (!(pv->l0 > 0) || !cs_all_finite(target, 3 * (size_t)pv->nj))
            st = cs_error_set(err, CS_ERR_INVALID, "kit: the target joints span no length");
    }
    cs_newton_def nd = csi_kit_rational_newton_def(r);
    cs_model m = cs_linkage_model(pv->lk);
    if (st == CS_OK && !(pv->newton = cs_newton_create(&m, cs_linkage_fixed(pv->lk), &nd, err)))
        st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK && (!(pv->saddle = cs_linkage_snapshot_create(pv->lk, err)) ||
                        !(pv->side = cs_linkage_snapshot_create(pv->lk, err))))
        st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK) st = cs_kit_rational_set(r, pv->q_last, err);
    if (st == CS_OK) st = equilibrium(pv, "rest", NULL, err);
    if (st == CS_OK && (!(pv->warm_r = cs_linkage_snapshot_create(pv->lk, err)) ||
                        !(pv->last_r = cs_linkage_snapshot_create(pv->lk, err)) ||
                        !(pv->cont_r = cs_linkage_snapshot_create(pv->lk, err)) ||
                        !(pv->trial_r = cs_linkage_snapshot_create(pv->lk, err))))
        st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK) {
        memcpy(pv->x, cs_linkage_state(pv->lk), sizeof(double) * n);
        cs_deploy_def dd = def->deploy;
        st = cs_linkage_deploy(pv->lk, pv->x, &dd, NULL, err);
        if (st > CS_OK) {
            char msg[CS_ERROR_MSG_LEN];
            snprintf(msg, sizeof msg, "%s", err ? err->message : cs_status_name(st));
            st = cs_error_set(err, st, "kit: the start deployment: %s", msg);
        }
    }
    if (st == CS_OK && (!(pv->warm_d = cs_linkage_snapshot_create(pv->lk, err)) ||
                        !(pv->last_d = cs_linkage_snapshot_create(pv->lk, err)) ||
                        !(pv->cont_d = cs_linkage_snapshot_create(pv->lk, err))))
        st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK) {
        pv->E0 = cs_linkage_energy(pv->lk, cs_linkage_state(pv->lk), NULL);
        if (!(pv->E0 > 0) || !isfinite(pv->E0))
            st = cs_error_set(err, CS_ERR_INVALID, "kit: the deployed start has no elastic energy (%g J) to scale by",
                              pv->E0);
    }
    if (st != CS_OK) cs_kit_preserve_destroy(&pv);
    return pv;
}

void cs_kit_preserve_destroy(cs_kit_preserve **pv)
{
    if (!pv || !*pv) return;
    cs_kit_preserve *p = *pv;
    cs_newton_destroy(&p->newton);
    cs_linkage_snapshot_destroy(&p->warm_r), cs_linkage_snapshot_destroy(&p->warm_d);
    cs_linkage_snapshot_destroy(&p->trial_r), cs_linkage_snapshot_destroy(&p->last_r);
    cs_linkage_snapshot_destroy(&p->last_d), cs_linkage_snapshot_destroy(&p->cont_r);
    cs_linkage_snapshot_destroy(&p->cont_d), cs_linkage_snapshot_destroy(&p->saddle);
    cs_linkage_snapshot_destroy(&p->side);
    cs_linkage_modes_destroy(&p->modes);
    cs_free(p->target);
    cs_free(p);
    *pv = NULL;
}

void cs_kit_preserve_follow(cs_kit_preserve *pv, bool follow) { pv->follow = follow; }
double cs_kit_preserve_energy0(const cs_kit_preserve *pv) { return pv->E0; }
double cs_kit_preserve_length(const cs_kit_preserve *pv) { return pv->l0; }
cs_kit_rational *cs_kit_preserve_rational(const cs_kit_preserve *pv) { return pv->r; }

void cs_kit_preserve_accept(cs_kit_preserve *pv)
{
    cs_linkage_snapshot *t = pv->warm_r;
    pv->warm_r = pv->last_r, pv->last_r = t;
    t = pv->warm_d, pv->warm_d = pv->last_d, pv->last_d = t;
    memcpy(pv->q_warm, pv->q_last, sizeof(double) * (size_t)pv->nv);
    /* both pairs hold the accepted equilibria again */
    cs_linkage_snapshot_restore(pv->warm_r, pv->lk);
    cs_linkage_snapshot_save(pv->last_r, pv->lk);
    cs_linkage_snapshot_restore(pv->warm_d, pv->lk);
    cs_linkage_snapshot_save(pv->last_d, pv->lk);
}

cs_status cs_kit_preserve_restore(cs_kit_preserve *pv, bool deployed, cs_error *err)
{
    cs_status st = cs_kit_rational_set(pv->r, pv->q_warm, err);
    if (st == CS_OK) cs_linkage_snapshot_restore(deployed ? pv->warm_d : pv->warm_r, pv->lk);
    return st;
}

/* The adjoint of F through the equilibrium the linkage is at (design note, Appendix B.1): with
 * gx = ∂F/∂x (n entries, consumed: its fixed entries are zeroed), one back-solve H_ff λ = ∂F/∂x_f
 * with the solve's factorization, then gp += ∂E/∂p / E0 − λᵀ ∂²E/∂x_f∂p. */
static cs_status adjoint(cs_kit_preserve *pv, double *gx, cs_error *err)
{
    const double *x = cs_linkage_state(pv->lk);
    const bool *fixed = cs_linkage_fixed(pv->lk);
    cs_status st = cs_linkage_param_gradient(pv->lk, x, pv->tmp, err);
    if (st != CS_OK) return st;
    for (int64_t i = 0; i < pv->np; ++i) pv->gp[i] += pv->tmp[i] / pv->E0;
    for (int64_t i = 0; i < pv->n; ++i)
        if (fixed[i]) gx[i] = 0;
    if ((st = cs_newton_solve_last(pv->newton, gx, pv->lam, err)) != CS_OK) return st;
    if ((st = cs_linkage_mixed_vjp(pv->lk, x, pv->lam, pv->tmp, err)) != CS_OK) return st;
    for (int64_t i = 0; i < pv->np; ++i) pv->gp[i] -= pv->tmp[i];
    return CS_OK;
}

/* T = (1/(2 n_j l0²)) Σ_j ‖x_j − x̂_j‖² at the linkage's state, its gradient added into gx (may be
 * NULL) with weight w. */
static double target_term(cs_kit_preserve *pv, double *gx, double w)
{
    const double *x = cs_linkage_state(pv->lk);
    double s = 0, c = 1 / ((double)pv->nj * pv->l0 * pv->l0);
    for (int64_t j = 0; j < pv->nj; ++j) {
        int64_t v = cs_linkage_joint_var(pv->lk, j) + CS_LINKAGE_P;
        for (int k = 0; k < 3; ++k) {
            double d = x[v + k] - pv->target[3 * j + k];
            s += d * d;
            if (gx) gx[v + k] += w * c * d;
        }
    }
    return 0.5 * c * s;
}

/* Both equilibria at q̃ from the states from_r and from_d; on success the last successful evaluation
 * (last_r, last_d, q_last) is this one. */
static cs_status solve_pair(cs_kit_preserve *pv, const double *qt, const cs_linkage_snapshot *from_r,
                            const cs_linkage_snapshot *from_d, cs_kit_preserve_eval *ev, double *grad, cs_error *err)
{
    cs_kit_preserve_eval e;
    memset(&e, 0, sizeof e);
    cs_status st = cs_kit_rational_set(pv->r, qt, err);
    if (st != CS_OK) return st;
    if (grad) memset(pv->gp, 0, sizeof(double) * (size_t)pv->np);
    /* the rest (assembly) equilibrium x_r (eq. 5.10): ∂F/∂x_f there is ∇_f E/E0, the solve's residual */
    cs_linkage_snapshot_restore(from_r, pv->lk);
    if ((st = equilibrium(pv, "rest", &e.newton_iterations, err)) != CS_OK) return st;
    const double *x = cs_linkage_state(pv->lk);
    e.rest_energy = cs_linkage_energy(pv->lk, x, NULL);
    if (grad) {
        if ((st = cs_linkage_gradient(pv->lk, x, pv->gx, err)) != CS_OK) return st;
        for (int64_t i = 0; i < pv->n; ++i) pv->gx[i] /= pv->E0;
        if ((st = adjoint(pv, pv->gx, err)) != CS_OK) return st;
    }
    cs_linkage_snapshot_save(pv->trial_r, pv->lk);
    /* the deployed equilibrium x_d at the same rest quantities, ᾱ held at the deployed angle */
    cs_linkage_snapshot_restore(from_d, pv->lk);
    if ((st = equilibrium(pv, "deployed", &e.newton_iterations, err)) != CS_OK) return st;
    x = cs_linkage_state(pv->lk);
    e.energy = cs_linkage_energy(pv->lk, x, NULL);
    if (grad) {
        if ((st = cs_linkage_gradient(pv->lk, x, pv->gx, err)) != CS_OK) return st;
        for (int64_t i = 0; i < pv->n; ++i) pv->gx[i] /= pv->E0;
    }
    double T = target_term(pv, grad ? pv->gx : NULL, pv->def.w_target);
    if (grad) {
        if ((st = adjoint(pv, pv->gx, err)) != CS_OK) return st;
        cs_kit_rational_rest_vjp(pv->r, qt, pv->gp, grad);
    }
    e.energy_term = (e.rest_energy + e.energy) / pv->E0;
    e.target_term = pv->def.w_target * T;
    e.F = e.energy_term + e.target_term;
    e.deviation = sqrt(2 * T);
    if (!isfinite(e.F)) return cs_error_set(err, CS_NOT_CONVERGED, "kit: the preservation energy is not finite");
    memcpy(pv->q_last, qt, sizeof(double) * (size_t)pv->nv);
    cs_linkage_snapshot *t = pv->last_r;
    pv->last_r = pv->trial_r, pv->trial_r = t;
    cs_linkage_snapshot_save(pv->last_d, pv->lk);
    if (ev) *ev = e;
    return CS_OK;
}

/* Copy the last successful evaluation's equilibria into to_r, to_d. */
static void save_last(cs_kit_preserve *pv, cs_linkage_snapshot *to_r, cs_linkage_snapshot *to_d)
{
    cs_linkage_snapshot_restore(pv->last_r, pv->lk);
    cs_linkage_snapshot_save(to_r, pv->lk);
    cs_linkage_snapshot_restore(pv->last_d, pv->lk);
    cs_linkage_snapshot_save(to_d, pv->lk);
}

/* Smallest fraction of the way from the warm start's q̃ that an evaluation's continuation tries. */
#define MIN_SUBSTEP (1.0 / 16)

cs_status cs_kit_preserve_evaluate(cs_kit_preserve *pv, const double *qt, cs_kit_preserve_eval *ev, double *grad,
                                   cs_error *err)
{
    CS_ASSERT(pv && qt);
    int iterations = 0;
    cs_kit_preserve_eval e;
    cs_status st = solve_pair(pv, qt, pv->warm_r, pv->warm_d, &e, grad, err);
    iterations += e.newton_iterations;
    if (st == CS_NOT_CONVERGED) {
        /* continuation from the warm start along the straight line in q̃, halving the step after a
         * failed solve (design note "Warm starts"); the warm start itself stays */
        cs_linkage_snapshot_restore(pv->warm_r, pv->lk);
        cs_linkage_snapshot_save(pv->cont_r, pv->lk);
        cs_linkage_snapshot_restore(pv->warm_d, pv->lk);
        cs_linkage_snapshot_save(pv->cont_d, pv->lk);
        double t = 0, dt = 0.5;
        while (t < 1 && dt >= MIN_SUBSTEP) {
            double u = fmin(1, t + dt);
            for (int64_t i = 0; i < pv->nv; ++i) pv->q_step[i] = u == 1 ? qt[i] : pv->q_warm[i] + u * (qt[i] - pv->q_warm[i]);
            memset(&e, 0, sizeof e);
            st = solve_pair(pv, pv->q_step, pv->cont_r, pv->cont_d, &e, u == 1 ? grad : NULL, err);
            iterations += e.newton_iterations;
            if (st < CS_OK) break;
            if (st == CS_OK) {
                t = u, dt *= 2;
                if (t < 1) save_last(pv, pv->cont_r, pv->cont_d);
            } else {
                dt *= 0.5;
            }
        }
        if (st == CS_OK && t < 1) st = cs_error_set(err, CS_NOT_CONVERGED, "kit: no continuation step reached q~");
    }
    if (st != CS_OK) return st;
    e.newton_iterations = iterations;
    if (pv->follow) cs_kit_preserve_accept(pv);
    if (ev) *ev = e;
    return CS_OK;
}

cs_status cs_kit_design_reach_in(cs_kit_design d, const double *qt, int min_steps, int *steps, cs_error *err)
{
    CS_ASSERT(d.family && qt);
    const cs_kit_family *f = d.family;
    if (!f->following(d.self))
        return cs_error_set(err, CS_ERR_INVALID, "kit: reaching a q~ needs the warm starts to follow");
    if (min_steps < 1) return cs_error_set(err, CS_ERR_INVALID, "kit: reaching a q~ takes at least one step");
    int64_t nv = cs_kit_rational_nvars(f->rational(d.self));
    double *from = cs_malloc(sizeof(double) * 2 * (size_t)nv);
    if (!from) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    double *q = from + nv, t = 0, dmax = 1.0 / min_steps, dt = dmax;
    memcpy(from, f->warm_q(d.self), sizeof(double) * (size_t)nv);
    int n = 0;
    cs_status st = CS_OK;
    while (t < 1) {
        /* (the last step ends at q̃ itself, bitwise) */
        double u = t + dt > 1 - 1e-9 * dmax ? 1 : t + dt;
        for (int64_t i = 0; i < nv; ++i) q[i] = u == 1 ? qt[i] : from[i] + u * (qt[i] - from[i]);
        st = f->evaluate(d.self, q, NULL, NULL, err);
        n++;
        if (st < CS_OK) break;
        if (st == CS_OK) t = u, dt = fmin(dmax, 2 * dt);
        else if ((dt *= 0.5) < dmax / 64) break;
    }
    if (steps) *steps = n;
    cs_free(from);
    return st;
}

cs_status cs_kit_design_reach(cs_kit_design d, const double *qt, int *steps, cs_error *err)
{
    return cs_kit_design_reach_in(d, qt, 1, steps, err);
}

cs_status cs_kit_preserve_reach(cs_kit_preserve *pv, const double *qt, int *steps, cs_error *err)
{
    CS_ASSERT(pv && qt);
    return cs_kit_design_reach(cs_kit_preserve_design(pv), qt, steps, err);
}

/* ---------------------------------------------------------------------------------- */
/* C-shells as a structure family of the stages (design note "structure families") */

static cs_kit_rational *pv_rational(void *self) { return ((cs_kit_preserve *)self)->r; }

static cs_status pv_evaluate(void *self, const double *qt, cs_kit_preserve_eval *ev, double *grad, cs_error *err)
{
    return cs_kit_preserve_evaluate(self, qt, ev, grad, err);
}

static void pv_accept(void *self) { cs_kit_preserve_accept(self); }
static bool pv_following(const void *self) { return ((const cs_kit_preserve *)self)->follow; }
static void pv_follow(void *self, bool on) { cs_kit_preserve_follow(self, on); }
static const double *pv_warm_q(const void *self) { return ((const cs_kit_preserve *)self)->q_warm; }

/* The warm start as numbers: q̃, then its rest and deployed snapshots. */
static int64_t pv_warm_size(const void *self)
{
    const cs_kit_preserve *pv = self;
    int64_t a, b;
    cs_linkage_snapshot_data(pv->warm_r, &a);
    cs_linkage_snapshot_data(pv->warm_d, &b);
    return pv->nv + a + b;
}

static void pv_warm_get(const void *self, double *values)
{
    const cs_kit_preserve *pv = self;
    int64_t a, b;
    const double *r = cs_linkage_snapshot_data(pv->warm_r, &a), *d = cs_linkage_snapshot_data(pv->warm_d, &b);
    memcpy(values, pv->q_warm, sizeof(double) * (size_t)pv->nv);
    memcpy(values + pv->nv, r, sizeof(double) * (size_t)a);
    memcpy(values + pv->nv + a, d, sizeof(double) * (size_t)b);
}

/* Both pairs of equilibria made the given ones (as cs_kit_preserve_accept leaves them). */
static cs_status pv_warm_set(void *self, const double *v, cs_error *err)
{
    cs_kit_preserve *pv = self;
    int64_t a, b;
    cs_linkage_snapshot_data(pv->warm_r, &a), cs_linkage_snapshot_data(pv->warm_d, &b);
    memcpy(pv->q_warm, v, sizeof(double) * (size_t)pv->nv);
    memcpy(pv->q_last, v, sizeof(double) * (size_t)pv->nv);
    cs_status st;
    if ((st = cs_linkage_snapshot_set_data(pv->warm_r, v + pv->nv, a, err)) == CS_OK &&
        (st = cs_linkage_snapshot_set_data(pv->last_r, v + pv->nv, a, err)) == CS_OK &&
        (st = cs_linkage_snapshot_set_data(pv->warm_d, v + pv->nv + a, b, err)) == CS_OK)
        st = cs_linkage_snapshot_set_data(pv->last_d, v + pv->nv + a, b, err);
    return st;
}

static cs_status pv_restore(void *self, cs_error *err) { return cs_kit_preserve_restore(self, false, err); }

static void pv_solve_stats(const void *self, int64_t *solves, double *seconds)
{
    cs_kit_preserve_solve_stats(self, solves, seconds);
}

static const cs_kit_family cshell_family = {
    .name = "C-shell",         .rational = pv_rational,   .evaluate = pv_evaluate,       .accept = pv_accept,
    .following = pv_following, .follow = pv_follow,       .warm_q = pv_warm_q,           .warm_size = pv_warm_size,
    .warm_get = pv_warm_get,   .warm_set = pv_warm_set,   .restore = pv_restore,         .solve_stats = pv_solve_stats,
};

cs_kit_design cs_kit_preserve_design(cs_kit_preserve *pv)
{
    CS_ASSERT(pv);
    return (cs_kit_design){&cshell_family, pv};
}

/* ---------------------------------------------------------------------------------- */
/* A design set up by another process (cshell/kit.h design note "designs at once"): only its
 * rationalization here, for its share of q̃, its elements and bounds; this process never evaluates
 * it, so that its warm starts, accepting and following are the other process's. */

static cs_kit_rational *far_rational(void *self) { return self; }

static cs_status far_evaluate(void *self, const double *qt, cs_kit_preserve_eval *ev, double *grad, cs_error *err)
{
    (void)self, (void)qt, (void)ev, (void)grad;
    return cs_error_set(err, CS_ERR_INVALID, "kit: a design set up by another process is not evaluated here");
}

static void far_accept(void *self) { (void)self; }
static bool far_following(const void *self) { return (void)self, true; }
static void far_follow(void *self, bool on) { (void)self, (void)on; }
static const double *far_warm_q(const void *self) { return cs_kit_rational_q0(self); }
static int64_t far_warm_size(const void *self) { return (void)self, 0; }
static void far_warm_get(const void *self, double *values) { (void)self, (void)values; }

static cs_status far_warm_set(void *self, const double *values, cs_error *err)
{
    (void)self, (void)values, (void)err;
    return CS_OK;
}

static cs_status far_restore(void *self, cs_error *err)
{
    (void)self, (void)err;
    return CS_OK;
}

static void far_solve_stats(const void *self, int64_t *solves, double *seconds)
{
    (void)self;
    if (solves) *solves = 0;
    if (seconds) *seconds = 0;
}

static const cs_kit_family elsewhere_family = {
    .name = "elsewhere",        .rational = far_rational, .evaluate = far_evaluate,   .accept = far_accept,
    .following = far_following, .follow = far_follow,     .warm_q = far_warm_q,       .warm_size = far_warm_size,
    .warm_get = far_warm_get,   .warm_set = far_warm_set, .restore = far_restore,     .solve_stats = far_solve_stats,
};

cs_kit_design cs_kit_design_elsewhere(cs_kit_rational *r)
{
    CS_ASSERT(r);
    return (cs_kit_design){&elsewhere_family, r};
}

bool cs_kit_design_is_elsewhere(cs_kit_design d) { return d.family == &elsewhere_family; }

/* ---------------------------------------------------------------------------------- */
/* The two stages */

cs_kit_opt_def cs_kit_opt_def_default(void)
{
    cs_kit_opt_def d;
    memset(&d, 0, sizeof d);
    d.optimizer = cs_opt_def_default();
    d.optimizer.method = CS_OPT_NEWTON_CG;
    d.optimizer.gtol = 1e-7;
    d.optimizer.ftol_rel = 1e-7;
    d.optimizer.ftol_window = 5;
    d.optimizer.radius0 = 0.05;
    d.parallel.threads = 1, d.parallel.rank = 0, d.parallel.nprocs = 1;
    d.weight_rounds = 1, d.weight_growth = 10, d.snap_steps = 8;
    return d;
}

struct cs_kit_opt {
    int nd;
    cs_kit_design *des; /* the designs (design note "structure families") */
    int64_t *var0;
    cs_kit_projection *pr;
    cs_kit_opt_def def;
    int64_t nv, nval;
    bool *angle;                /* per entry of q̃: a corner angle */
    double *lo, *hi, *scale;    /* q̃ bounds and the optimizer's units (l_ρ for lengths, 1 for angles) */
    double *vlo, *vhi, *vscale; /* the same for the part values */
    double *qt, *g, *gv, *v, *z;
    int stage;
    int64_t base_iterations, base_evaluations;
    int64_t round_iterations, round_evaluations; /* stage 1: those of the earlier rounds (the rows count on) */
    double t0, round_seconds;
    bool reassigned; /* stage 1: the last iteration changed the assignment (the run restarts) */
    bool user_stop;
    cs_kit_opt_row last; /* the components of the last successful evaluation, at last_z */
    cs_kit_opt_row iter; /* those of the last accepted iterate */
    double *last_z;
    /* designs at once (design note "designs at once"): this process's designs [first, end), every
     * design's block in share (cs_kit_parallel_layout), and the argument of the designs' job */
    int first, end;
    double *share;
    int64_t share_cap, *off;
    bool want_grad;
    const double *at;
    bool local; /* every design outside [first, end) is set up elsewhere: no warm starts to share */
};

void cs_kit_opt_destroy(cs_kit_opt **o)
{
    if (!o || !*o) return;
    cs_free((*o)->var0), cs_free((*o)->lo), cs_free((*o)->des), cs_free((*o)->angle);
    cs_free((*o)->share), cs_free((*o)->off);
    cs_free(*o);
    *o = NULL;
}

int64_t cs_kit_opt_nvars(const cs_kit_opt *o) { return o->nv; }

void cs_kit_opt_bounds(const cs_kit_opt *o, double *lo, double *hi)
{
    if (lo) memcpy(lo, o->lo, sizeof(double) * (size_t)o->nv);
    if (hi) memcpy(hi, o->hi, sizeof(double) * (size_t)o->nv);
}

void cs_kit_opt_follow(cs_kit_opt *o, bool follow)
{
    for (int k = 0; k < o->nd; ++k) o->des[k].family->follow(o->des[k].self, follow);
}

/* Bounds shared by every element of a kind (Appendix B.3: then every part lies within them too). */
static void make_bounds(cs_kit_opt *o, const double *qt)
{
    double lmin = INFINITY, lmax = 0, amax = 0, piece = 0, lrho = cs_kit_projection_length_scale(o->pr);
    for (int k = 0; k < o->nd; ++k) {
        cs_kit_rational *r = o->des[k].family->rational(o->des[k].self);
        const cs_kit_element *el = cs_kit_rational_elements(r);
        piece = fmax(piece, csi_kit_rational_min_length(r));
        for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
            for (int a = 0; a < cs_kit_kind_size(el[i].kind); ++a) {
                int64_t v = o->var0[k] + el[i].var + a;
                double x = qt[v];
                o->angle[v] = el[i].kind == CS_KIT_ANGULAR;
                if (o->angle[v]) amax = fmax(amax, fabs(x)), o->scale[v] = 1;
                else lmin = fmin(lmin, x), lmax = fmax(lmax, x), o->scale[v] = lrho;
            }
    }
    double llo = o->def.length_min > 0 ? o->def.length_min : fmin(lmin, fmax(0.5 * lmin, 1.05 * piece));
    double lhi = o->def.length_max > 0 ? o->def.length_max : 2 * lmax;
    double ahi = o->def.angle_max > 0 ? o->def.angle_max : fmin(0.95 * CS_PI, 2 * amax + 0.1);
    for (int64_t v = 0; v < o->nv; ++v) o->lo[v] = o->angle[v] ? -ahi : llo, o->hi[v] = o->angle[v] ? ahi : lhi;
    /* the parts: linear and end lengths in [llo, lhi], angles in [0, ahi] (unsigned) */
    int64_t off = 0;
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) {
        int64_t m = cs_kit_projection_nparts(o->pr, (cs_kit_kind)kind) * cs_kit_kind_size((cs_kit_kind)kind);
        for (int64_t a = 0; a < m; ++a, ++off) {
            bool angle = kind == CS_KIT_ANGULAR;
            o->vlo[off] = angle ? 0 : llo, o->vhi[off] = angle ? ahi : lhi, o->vscale[off] = angle ? 1 : lrho;
        }
    }
}

cs_kit_opt *cs_kit_opt_create_designs(int ndesigns, const cs_kit_design *designs, cs_kit_projection *pr,
                                      const double *qt, const cs_kit_opt_def *def, cs_error *err)
{
    CS_ASSERT(designs && pr && qt && def && ndesigns >= 1);
    if (ndesigns > CS_KIT_OPT_MAX_DESIGNS) {
        cs_error_set(err, CS_ERR_INVALID, "kit optimization: at most %d designs", CS_KIT_OPT_MAX_DESIGNS);
        return NULL;
    }
    const cs_kit_parallel *par = &def->parallel;
    if (par->threads < 1 || par->nprocs < 1 || par->rank < 0 || par->rank >= par->nprocs ||
        (par->nprocs > 1 && !par->gather)) {
        cs_error_set(err, CS_ERR_INVALID, "kit optimization: parallel: threads and processes must be >= 1, the rank "
                                          "one of the processes and a gather given for several");
        return NULL;
    }
    if (def->weight_rounds < 1 || !(def->weight_growth >= 1) || !isfinite(def->weight_growth) || def->snap_steps < 1) {
        cs_error_set(err, CS_ERR_INVALID, "kit optimization: weight_rounds and snap_steps must be >= 1 and "
                                          "weight_growth a finite number >= 1");
        return NULL;
    }
    if (!(cs_kit_projection_length_scale(pr) > 0)) {
        cs_error_set(err, CS_ERR_INVALID, "kit optimization: the projection has not been solved");
        return NULL;
    }
    cs_kit_opt *o = cs_calloc(1, sizeof *o);
    bool ok = o != NULL;
    if (ok) {
        o->nd = ndesigns, o->pr = pr, o->def = *def;
        o->des = cs_malloc(sizeof *o->des * (size_t)ndesigns);
        o->var0 = cs_malloc(sizeof(int64_t) * (size_t)ndesigns);
        o->off = cs_malloc(sizeof(int64_t) * (size_t)(ndesigns + 1));
        ok = o->des && o->var0 && o->off;
        if (ok) {
            o->first = csi_kit_parallel_first(ndesigns, par->rank, par->nprocs);
            o->end = csi_kit_parallel_first(ndesigns, par->rank + 1, par->nprocs);
        }
    }
    int far = 0;
    for (int k = 0; ok && k < ndesigns; ++k) {
        CS_ASSERT(designs[k].family && designs[k].self);
        o->des[k] = designs[k], o->var0[k] = o->nv;
        o->nv += cs_kit_rational_nvars(designs[k].family->rational(designs[k].self));
        far += cs_kit_design_is_elsewhere(designs[k]);
    }
    if (ok) {
        bool inside = false;
        for (int k = o->first; k < o->end; ++k) inside = inside || cs_kit_design_is_elsewhere(designs[k]);
        o->local = par->own_designs;
        if (inside || far != (o->local ? ndesigns - (o->end - o->first) : 0)) {
            cs_kit_opt_destroy(&o);
            cs_error_set(err, CS_ERR_INVALID, "kit optimization: the designs set up elsewhere must be exactly those "
                                              "outside this process's block with own_designs, else none");
            return NULL;
        }
    }
    if (ok) {
        o->nval = cs_kit_projection_nvalues(pr);
        size_t n = (size_t)o->nv, m = (size_t)o->nval;
        o->lo = cs_malloc(sizeof(double) * (7 * n + 6 * m + 2)); /* last_z: n + m, either stage */
        o->angle = cs_calloc(n + 1, sizeof(bool));
        ok = o->lo && o->angle;
    }
    if (!ok) {
        cs_kit_opt_destroy(&o);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    o->hi = o->lo + o->nv, o->scale = o->hi + o->nv, o->qt = o->scale + o->nv, o->g = o->qt + o->nv;
    o->z = o->g + o->nv, o->last_z = o->z + o->nv;
    o->vlo = o->last_z + o->nv + o->nval, o->vhi = o->vlo + o->nval, o->vscale = o->vhi + o->nval, o->gv = o->vscale + o->nval;
    o->v = o->gv + o->nval;
    memcpy(o->qt, qt, sizeof(double) * (size_t)o->nv);
    make_bounds(o, qt);
    return o;
}

cs_kit_opt *cs_kit_opt_create(int ndesigns, cs_kit_preserve *const *designs, cs_kit_projection *pr,
                              const double *qt, const cs_kit_opt_def *def, cs_error *err)
{
    CS_ASSERT(designs && ndesigns >= 1);
    cs_kit_design d[CS_KIT_OPT_MAX_DESIGNS];
    for (int k = 0; k < ndesigns && k < CS_KIT_OPT_MAX_DESIGNS; ++k) d[k] = cs_kit_preserve_design(designs[k]);
    return cs_kit_opt_create_designs(ndesigns, d, pr, qt, def, err);
}

/* ---------------------------------------------------------------------------------- */
/* Designs at once (design note "designs at once") */

/* fn on this process's designs (size[k] values each), its threads at once, then every design's block
 * on every process; the status and message of the first design in order that did not return CS_OK. */
static cs_status for_designs(cs_kit_opt *o, cs_kit_design_fn fn, const int64_t *size, cs_error *err)
{
    int64_t n = cs_kit_parallel_layout(o->nd, size, o->off);
    if (n > o->share_cap) {
        double *b = cs_realloc(o->share, sizeof(double) * (size_t)n);
        if (!b) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        o->share = b, o->share_cap = n;
    }
    return cs_kit_parallel_designs(&o->def.parallel, o->nd, fn, o, o->share, o->off, err);
}

/* Design k's values in the shared blocks. */
static const double *design_values(const cs_kit_opt *o, int k) { return cs_kit_parallel_values(o->share, o->off, k); }

static int64_t design_nvars(const cs_kit_opt *o, int k)
{
    return cs_kit_rational_nvars(o->des[k].family->rational(o->des[k].self));
}

/* F_k at q̃ (o->qt) and when want_grad its gradient. */
static cs_status eval_design(void *ctx, int k, double *values, cs_error *err)
{
    cs_kit_opt *o = ctx;
    cs_kit_preserve_eval ev;
    cs_status st = o->des[k].family->evaluate(o->des[k].self, o->qt + o->var0[k], &ev, o->want_grad ? values + 1 : NULL,
                                               err);
    values[0] = st == CS_OK ? ev.F : 0;
    return st;
}

/* Σ_k F_k at q̃ (o->qt), added in design order, its gradient into o->g when grad. */
static cs_status designs_eval(cs_kit_opt *o, bool grad, double *F, cs_error *err)
{
    int64_t size[CS_KIT_OPT_MAX_DESIGNS];
    for (int k = 0; k < o->nd; ++k) size[k] = 1 + (grad ? design_nvars(o, k) : 0);
    o->want_grad = grad;
    *F = 0;
    cs_status st = for_designs(o, eval_design, size, err);
    if (st != CS_OK) return st;
    for (int k = 0; k < o->nd; ++k) {
        const double *v = design_values(o, k);
        *F += v[0];
        if (grad) memcpy(o->g + o->var0[k], v + 1, sizeof(double) * (size_t)design_nvars(o, k));
    }
    return CS_OK;
}

static cs_status reach_design(void *ctx, int k, double *values, cs_error *err)
{
    cs_kit_opt *o = ctx;
    (void)values;
    return cs_kit_design_reach_in(o->des[k], o->at + o->var0[k], o->def.snap_steps, NULL, err);
}

static cs_status pack_warm(void *ctx, int k, double *values, cs_error *err)
{
    cs_kit_opt *o = ctx;
    (void)err;
    o->des[k].family->warm_get(o->des[k].self, values);
    return CS_OK;
}

/* Every design's warm start on every process, each design's last successful evaluation made it too
 * (as accepting leaves them), from the process that evaluates it. */
static cs_status share_warm(cs_kit_opt *o, cs_error *err)
{
    if (o->local) return CS_OK; /* each design stays on the one process that holds it */
    int64_t size[CS_KIT_OPT_MAX_DESIGNS];
    for (int k = 0; k < o->nd; ++k) size[k] = o->des[k].family->warm_size(o->des[k].self);
    cs_status st = for_designs(o, pack_warm, size, err);
    for (int k = 0; k < o->nd && st == CS_OK; ++k) st = o->des[k].family->warm_set(o->des[k].self, design_values(o, k), err);
    return st;
}

/* The values of a measured design: whether it was reached and evaluated, then its F and terms. */
enum { M_OK, M_F, M_ENERGY_TERM, M_TARGET_TERM, M_REST_ENERGY, M_ENERGY, M_DEVIATION, M_NEWTON, M_COUNT };

static cs_status measure_design(void *ctx, int k, double *values, cs_error *err)
{
    cs_kit_opt *o = ctx;
    cs_kit_preserve_eval ev;
    memset(&ev, 0, sizeof ev);
    const double *q = o->at + o->var0[k];
    bool ok = cs_kit_design_reach_in(o->des[k], q, o->def.snap_steps, NULL, err) == CS_OK &&
              o->des[k].family->evaluate(o->des[k].self, q, &ev, NULL, err) == CS_OK;
    values[M_OK] = ok, values[M_F] = ev.F, values[M_ENERGY_TERM] = ev.energy_term;
    values[M_TARGET_TERM] = ev.target_term, values[M_REST_ENERGY] = ev.rest_energy, values[M_ENERGY] = ev.energy;
    values[M_DEVIATION] = ev.deviation, values[M_NEWTON] = ev.newton_iterations;
    cs_error_clear(err);
    return CS_OK;
}

cs_status cs_kit_opt_measure(cs_kit_opt *o, const double *qt, cs_kit_preserve_eval *ev, bool *ok, cs_error *err)
{
    CS_ASSERT(o && qt && ev && ok);
    int64_t size[CS_KIT_OPT_MAX_DESIGNS];
    for (int k = 0; k < o->nd; ++k) size[k] = M_COUNT;
    o->at = qt;
    cs_status st = for_designs(o, measure_design, size, err);
    for (int k = 0; k < o->nd && st == CS_OK; ++k) {
        const double *v = design_values(o, k);
        ok[k] = v[M_OK] != 0;
        ev[k] = (cs_kit_preserve_eval){.F = v[M_F], .energy_term = v[M_ENERGY_TERM], .target_term = v[M_TARGET_TERM],
                                       .rest_energy = v[M_REST_ENERGY], .energy = v[M_ENERGY],
                                       .deviation = v[M_DEVIATION], .newton_iterations = (int)v[M_NEWTON]};
    }
    return st == CS_OK ? share_warm(o, err) : st;
}

cs_status cs_kit_opt_stage1_eval(cs_kit_opt *o, const double *qt, double *J, double *F, double *P, double *grad,
                                 cs_error *err)
{
    memcpy(o->qt, qt, sizeof(double) * (size_t)o->nv);
    double f = 0, p = 0;
    cs_status st = designs_eval(o, grad != NULL, &f, err);
    if (st == CS_OK) st = cs_kit_projection_fixed(o->pr, o->qt, &p, grad, err);
    if (st != CS_OK) return st;
    for (int64_t i = 0; grad && i < o->nv; ++i) grad[i] += o->g[i];
    *J = f + p;
    if (F) *F = f;
    if (P) *P = p;
    return CS_OK;
}

cs_status cs_kit_opt_stage2_eval(cs_kit_opt *o, const double *v, double *J, double *grad, cs_error *err)
{
    cs_kit_projection_realize(o->pr, v, o->qt, o->qt);
    cs_status st = designs_eval(o, grad != NULL, J, err);
    if (st == CS_OK && grad) cs_kit_projection_realize_vjp(o->pr, o->g, grad);
    return st;
}

/* The optimizer's problem: z = (q̃ or the part values) / scale. */
static cs_status problem_eval(void *ctx, const double *z, double *f, double *grad, double *c, double *jac,
                              cs_error *err)
{
    (void)c, (void)jac;
    cs_kit_opt *o = ctx;
    int64_t n = o->stage == 1 ? o->nv : o->nval;
    const double *s = o->stage == 1 ? o->scale : o->vscale;
    double *u = o->stage == 1 ? o->z : o->v;
    for (int64_t i = 0; i < n; ++i) u[i] = z[i] * s[i];
    double F = 0, P = 0;
    cs_status st = o->stage == 1 ? cs_kit_opt_stage1_eval(o, u, f, &F, &P, grad, err)
                                 : cs_kit_opt_stage2_eval(o, u, f, grad, err);
    if (st != CS_OK) return st < 0 && st != CS_ERR_INVALID ? st : CS_NOT_CONVERGED;
    if (o->stage == 2) F = *f;
    for (int64_t i = 0; grad && i < n; ++i) grad[i] *= s[i];
    memcpy(o->last_z, z, sizeof(double) * (size_t)n);
    o->last.J = *f, o->last.F = F, o->last.P = P;
    return CS_OK;
}

static bool problem_iteration(void *ctx, const cs_opt_iteration *it)
{
    cs_kit_opt *o = ctx;
    int64_t n = o->stage == 1 ? o->nv : o->nval;
    cs_kit_opt_row row = o->last;
    if (memcmp(it->z, o->last_z, sizeof(double) * (size_t)n) != 0) row = o->iter; /* a rejected step */
    else
        for (int k = 0; k < o->nd; ++k) o->des[k].family->accept(o->des[k].self); /* the next trials start here */
    row.stage = o->stage, row.iteration = o->round_iterations + o->base_iterations + it->iteration, row.J = it->f;
    row.step = it->step_norm, row.evaluations = o->round_evaluations + o->base_evaluations + it->evaluations;
    row.seconds = o->round_seconds + cs_clock_seconds() - o->t0, row.reassigned = 0;
    row.weight = o->stage == 1 ? cs_kit_projection_weight(o->pr) : 0;
    if (o->stage == 1) {
        /* the assignment between iterations, at the accepted iterate (docs/kit.md "Stage 1") */
        for (int64_t i = 0; i < n; ++i) o->z[i] = it->z[i] * o->scale[i];
        double P;
        cs_error e;
        cs_kit_projection_refine(o->pr, o->z, &P, &row.reassigned, &e);
        o->reassigned = row.reassigned > 0;
    }
    o->iter = row;
    if (o->def.on_iteration && !o->def.on_iteration(o->def.ctx, &row)) o->user_stop = true;
    return !o->user_stop && !o->reassigned;
}

/* One stage from u (n entries, in/out, in the stage's units). */
static cs_status run_stage(cs_kit_opt *o, int stage, double *u, int64_t max_iterations, cs_opt_report *rep,
                           cs_error *err)
{
    int64_t n = stage == 1 ? o->nv : o->nval;
    const double *s = stage == 1 ? o->scale : o->vscale, *lo = stage == 1 ? o->lo : o->vlo,
                 *hi = stage == 1 ? o->hi : o->vhi;
    double *buf = cs_malloc(sizeof(double) * (3 * (size_t)n + 1));
    if (!buf) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    double *z = buf, *zl = buf + n, *zh = zl + n;
    for (int64_t i = 0; i < n; ++i) z[i] = u[i] / s[i], zl[i] = lo[i] / s[i], zh[i] = hi[i] / s[i];
    o->stage = stage, o->base_iterations = 0, o->base_evaluations = 0, o->t0 = cs_clock_seconds();
    o->user_stop = false;
    cs_opt_problem p = {n, 0, zl, zh, o, problem_eval, NULL, problem_iteration};
    cs_opt_report local;
    if (!rep) rep = &local;
    memset(rep, 0, sizeof *rep);
    cs_status st = CS_OK;
    /* the start (iteration 0), reached from the warm starts in shorter steps where one is too long
     * (stage 2 starts with every element on its part: a jump from stage 1's q̃) */
    double f;
    for (int64_t i = 0; i < n; ++i) z[i] = fmin(zh[i], fmax(zl[i], z[i]));
    if (stage == 2) {
        for (int64_t i = 0; i < n; ++i) o->v[i] = z[i] * s[i];
        cs_kit_projection_realize(o->pr, o->v, o->qt, o->qt);
    } else {
        for (int64_t i = 0; i < n; ++i) o->qt[i] = z[i] * s[i];
    }
    int64_t none[CS_KIT_OPT_MAX_DESIGNS] = {0};
    o->at = o->qt;
    st = for_designs(o, reach_design, none, err);
    if (st != CS_OK) { /* the report says so (its zeros would read as converged at J = 0) */
        rep->status = CS_OPT_FAILED_EVALUATIONS, rep->f = INFINITY, rep->failed_evaluations = 1;
        snprintf(rep->message, sizeof rep->message, "the start of stage %d cannot be reached: %.400s", stage,
                 err ? err->message : cs_status_name(st));
        cs_free(buf);
        return st;
    }
    /* during the run every evaluation starts from the accepted iterate's equilibria: a rejected trial
     * point's may lie on another branch */
    bool follow[CS_KIT_OPT_MAX_DESIGNS];
    for (int k = 0; k < o->nd; ++k) {
        const cs_kit_family *f = o->des[k].family;
        follow[k] = f->following(o->des[k].self), f->follow(o->des[k].self, false);
    }
    if ((st = problem_eval(o, z, &f, NULL, NULL, NULL, err)) != CS_OK) { /* (reached: cannot fail but by error) */
        cs_free(buf);
        return st < 0 ? st : cs_error_set(err, st, "kit optimization: the start of stage %d cannot be evaluated: %s",
                                          stage, err ? err->message : "");
    }
    for (int k = 0; k < o->nd; ++k) o->des[k].family->accept(o->des[k].self);
    cs_kit_opt_row row0 = o->last;
    o->iter = row0;
    row0.stage = stage, row0.iteration = o->round_iterations, row0.step = 0, row0.reassigned = 0;
    row0.evaluations = o->round_evaluations + 1, row0.seconds = o->round_seconds;
    row0.weight = stage == 1 ? cs_kit_projection_weight(o->pr) : 0;
    if (o->def.on_iteration && !o->def.on_iteration(o->def.ctx, &row0)) o->user_stop = true;
    double seconds = 0;
    int64_t failed = 0;
    while (!o->user_stop && o->base_iterations < max_iterations) {
        o->reassigned = false;
        cs_opt_def od = o->def.optimizer;
        od.max_iterations = max_iterations - o->base_iterations;
        st = cs_opt_minimize(&p, &od, z, rep, err);
        o->base_iterations += rep->iterations, o->base_evaluations += rep->evaluations;
        failed += rep->failed_evaluations, seconds += rep->seconds;
        if (st < 0 || !o->reassigned) break;
    }
    for (int k = 0; k < o->nd; ++k) o->des[k].family->follow(o->des[k].self, follow[k]);
    if (st >= CS_OK && o->reassigned && !o->user_stop) {
        /* the last iteration re-assigned and left no iteration for a restart */
        rep->status = CS_OPT_MAX_ITERATIONS, st = CS_NOT_CONVERGED;
        snprintf(rep->message, sizeof rep->message, "max_iterations (%lld) reached", (long long)max_iterations);
    }
    rep->iterations = o->base_iterations, rep->evaluations = o->base_evaluations + 1;
    rep->failed_evaluations = failed, rep->seconds = seconds;
    for (int64_t i = 0; i < n; ++i) u[i] = z[i] * s[i];
    cs_free(buf);
    cs_error e; /* (err keeps the stage's message) */
    cs_status shared = share_warm(o, &e);
    if (shared < CS_OK && err) *err = e;
    return shared < CS_OK ? shared : st;
}

/* Stage 1 as a continuation in w_c (docs/kit.md "Stage 1"): round r minimizes J with w_c γ^r from where
 * the last round ended, on an equal share of the iterations left, so that the elements are drawn onto
 * their parts gradually while F lets the rest of each design follow; the snap of stage 2 then moves
 * them little. One round is the plain relaxed problem (5.12). w_c is then restored to its start value,
 * so that projection energies reported before and after compare. */
cs_status cs_kit_opt_stage1(cs_kit_opt *o, double *qt, int64_t max_iterations, cs_opt_report *rep, cs_error *err)
{
    cs_opt_report local, round;
    if (!rep) rep = &local;
    memset(&round, 0, sizeof round);
    int rounds = o->def.weight_rounds;
    int64_t its = 0, evals = 0, failed = 0;
    double w0 = cs_kit_projection_weight(o->pr), w = w0, seconds = 0;
    cs_status st = CS_OK;
    o->round_iterations = o->round_evaluations = 0, o->round_seconds = 0, o->user_stop = false;
    for (int r = 0; r < rounds && !o->user_stop; ++r) {
        if (r > 0) cs_kit_projection_set_weight(o->pr, w *= o->def.weight_growth);
        st = run_stage(o, 1, qt, (max_iterations - its) / (rounds - r), &round, err);
        its += round.iterations, evals += round.evaluations, failed += round.failed_evaluations;
        seconds += round.seconds;
        o->round_iterations = its, o->round_evaluations = evals, o->round_seconds = seconds;
        if (st < CS_OK) break;
    }
    cs_kit_projection_set_weight(o->pr, w0);
    *rep = round; /* the last round's status and state, the runs' sums */
    rep->iterations = its, rep->evaluations = evals, rep->failed_evaluations = failed, rep->seconds = seconds;
    o->round_iterations = o->round_evaluations = 0, o->round_seconds = 0;
    if (st >= CS_OK) {
        double P;
        cs_status s2 = cs_kit_projection_refine(o->pr, qt, &P, NULL, err);
        if (s2 < CS_OK) st = s2;
    }
    return st;
}

cs_status cs_kit_opt_stage2(cs_kit_opt *o, double *values, int64_t max_iterations, cs_opt_report *rep, cs_error *err)
{
    cs_status st = run_stage(o, 2, values, max_iterations, rep, err);
    if (st >= CS_OK) {
        cs_status s2 = cs_kit_projection_set_values(o->pr, values, err);
        if (s2 != CS_OK) st = s2;
    }
    return st;
}

void cs_kit_opt_value_bounds(const cs_kit_opt *o, double *lo, double *hi)
{
    if (lo) memcpy(lo, o->vlo, sizeof(double) * (size_t)o->nval);
    if (hi) memcpy(hi, o->vhi, sizeof(double) * (size_t)o->nval);
}

int64_t cs_kit_preserve_branch_switches(const cs_kit_preserve *pv) { return pv->switches; }

void cs_kit_preserve_solve_stats(const cs_kit_preserve *pv, int64_t *solves, double *seconds)
{
    if (solves) *solves = pv->solves;
    if (seconds) *seconds = pv->solve_seconds;
}
