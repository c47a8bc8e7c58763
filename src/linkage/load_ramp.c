/* The load ramp of a linkage (include/cshell/linkage_loads.h): equilibrium solves at growing load
 * factors, the lowest eigenvalue of the reduced Hessian at each, and a bisection of the first
 * step that loses stability or exceeds the stress limit. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/linkage_loads.h"
#include "cshell/linkage_modes.h"

cs_load_ramp_def cs_load_ramp_def_default(void)
{
    cs_load_ramp_def d;
    memset(&d, 0, sizeof d);
    d.step = 0.25, d.growth = 1.5, d.lambda_max = 100, d.max_steps = 200, d.rel_tol = 1e-4;
    d.newton = cs_newton_def_default();
    return d;
}

typedef struct ramp {
    cs_linkage *lk;
    const cs_load_ramp_def *def;
    cs_newton *solver;
    cs_linkage_modes *modes;
    cs_linkage_snapshot *good; /* the last stable state */
    double *q, *mode;
    cs_load_ramp_report *rep;
} ramp;

/* Outcome of one trial factor. */
typedef enum { TRIAL_GOOD, TRIAL_CRITICAL, TRIAL_STRESS } trial_result;

/* Solve at λ from the last good state; on success *mu and *stress are its lowest eigenvalue and
 * largest stress. A numerical failure of the solve counts as critical (the bracket ends there). */
static cs_status trial(ramp *r, double lambda, trial_result *out, double *mu, double *stress, cs_error *err)
{
    cs_linkage_snapshot_restore(r->good, r->lk);
    memcpy(r->q, cs_linkage_state(r->lk), sizeof(double) * (size_t)cs_linkage_nvars(r->lk));
    cs_status st = cs_linkage_set_load_factor(r->lk, lambda, err);
    if (st != CS_OK) return st;
    cs_newton_report nr;
    memset(&nr, 0, sizeof nr);
    cs_error e2;
    st = cs_newton_solve(r->solver, r->q, &nr, &e2);
    r->rep->newton_iterations += nr.iterations;
    ++r->rep->steps;
    *out = TRIAL_CRITICAL;
    if (nr.cancelled) return cs_error_set(err, CS_NOT_CONVERGED, "load ramp: cancelled at load factor %g", lambda);
    if (st != CS_OK || !nr.stable) return CS_OK;
    cs_eigen_report er;
    memset(&er, 0, sizeof er);
    st = cs_linkage_modes_lowest(r->modes, r->lk, cs_newton_hessian(r->solver), 1, mu, r->mode, &er, &e2);
    if (er.cancelled) return cs_error_set(err, CS_NOT_CONVERGED, "load ramp: cancelled at load factor %g", lambda);
    if (st != CS_OK || !(*mu > 0)) return CS_OK;
    *stress = 0;
    if (r->def->materials) {
        st = cs_linkage_von_mises(r->lk, cs_linkage_state(r->lk), r->def->materials, NULL, stress, err);
        if (st != CS_OK) return st;
    }
    *out = r->def->stress_limit > 0 && *stress > r->def->stress_limit ? TRIAL_STRESS : TRIAL_GOOD;
    return CS_OK;
}

static void accept_good(ramp *r, double lambda, double mu, double stress)
{
    cs_linkage_snapshot_save(r->good, r->lk);
    r->rep->lambda_stable = lambda, r->rep->lowest_eigenvalue = mu, r->rep->max_stress = stress;
}

static cs_status run(ramp *r, cs_error *err)
{
    const cs_load_ramp_def *d = r->def;
    cs_load_ramp_report *rep = r->rep;
    double lo = cs_linkage_load_factor(r->lk), mu = 0, stress = 0, step = d->step;
    trial_result t;
    cs_status st = trial(r, lo, &t, &mu, &stress, err);
    if (st != CS_OK) return st;
    if (t != TRIAL_GOOD)
        return cs_error_set(err, CS_ERR_NUMERIC, "load ramp: the start (load factor %g) is not a stable equilibrium%s",
                            lo, t == TRIAL_STRESS ? " within the stress limit" : "");
    accept_good(r, lo, mu, stress);
    double hi = NAN;
    trial_result bad = TRIAL_GOOD;
    while (rep->steps < d->max_steps) {
        double next = isnan(hi) ? fmin(lo + step, d->lambda_max) : 0.5 * (lo + hi);
        st = trial(r, next, &t, &mu, &stress, err);
        if (st != CS_OK) return st;
        if (t == TRIAL_GOOD) {
            accept_good(r, next, mu, stress);
            lo = next, step *= d->growth;
            if (d->verbose)
                fprintf(stderr, "ramp: load factor %.6g stable, lowest eigenvalue %.6g, max stress %.6g MPa\n", next,
                        mu, stress * 1e-6);
            if (isnan(hi) && lo >= d->lambda_max) {
                rep->end = CS_RAMP_LAMBDA_MAX, rep->lambda_critical = lo;
                return CS_OK;
            }
        } else {
            hi = next, bad = t;
            if (d->verbose)
                fprintf(stderr, "ramp: load factor %.6g %s\n", next, t == TRIAL_STRESS ? "over the stress limit" : "unstable");
        }
        if (!isnan(hi) && hi - lo <= d->rel_tol * fabs(hi)) {
            rep->end = bad == TRIAL_STRESS ? CS_RAMP_STRESS : CS_RAMP_CRITICAL, rep->lambda_critical = hi;
            return CS_OK;
        }
    }
    rep->end = CS_RAMP_STEPS, rep->lambda_critical = isnan(hi) ? lo : hi;
    return CS_OK;
}

cs_status cs_linkage_load_ramp(cs_linkage *lk, const cs_load_ramp_def *def, double *mode, cs_load_ramp_report *rep,
                               cs_error *err)
{
    cs_load_ramp_def d = def ? *def : cs_load_ramp_def_default();
    if (!lk || !rep) return cs_error_set(err, CS_ERR_INVALID, "load ramp: NULL argument");
    memset(rep, 0, sizeof *rep);
    if (!(d.step > 0) || !isfinite(d.step) || !(d.growth >= 1) || !isfinite(d.growth) || !isfinite(d.lambda_max) ||
        d.max_steps < 1 || !(d.rel_tol > 0) || !(d.stress_limit >= 0) || (d.stress_limit > 0 && !d.materials))
        return cs_error_set(err, CS_ERR_INVALID, "load ramp: invalid options (step > 0, growth >= 1, rel_tol > 0, "
                                                 "a stress limit needs materials)");
    if (cs_linkage_set_load_factor(lk, cs_linkage_load_factor(lk), err) != CS_OK) return err ? err->status : CS_ERR_INVALID;
    double t0 = cs_clock_seconds();
    d.newton.stop_on_indefinite = true;
    cs_model model = cs_linkage_model(lk);
    const bool *fixed = d.fixed ? d.fixed : cs_linkage_fixed(lk);
    cs_linkage_modes_def md = cs_linkage_modes_def_default();
    md.fixed = fixed;
    md.eigen.cancel = d.newton.cancel, md.eigen.cancel_ctx = d.newton.cancel_ctx; /* one cancel stops the ramp */
    int64_t n = cs_linkage_nvars(lk);
    ramp r = {lk, &d, NULL, NULL, NULL, cs_malloc(sizeof(double) * (size_t)n),
              mode ? mode : cs_malloc(sizeof(double) * (size_t)n), rep};
    cs_status st = CS_OK;
    if (!r.q || !r.mode) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory in the load ramp");
    if (st == CS_OK && !(r.solver = cs_newton_create(&model, fixed, &d.newton, err))) st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK && !(r.modes = cs_linkage_modes_create(lk, &md, err))) st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK && !(r.good = cs_linkage_snapshot_create(lk, err))) st = err ? err->status : CS_ERR_NOMEM;
    if (st == CS_OK) st = run(&r, err);
    if (r.good) { /* leave the linkage at the last stable state, its eigenvector in mode */
        cs_linkage_snapshot_restore(r.good, lk);
        cs_linkage_set_load_factor(lk, rep->lambda_stable, NULL);
        if (st == CS_OK && mode) {
            double mu;
            cs_eigen_report er;
            cs_linkage_modes_lowest(r.modes, lk, NULL, 1, &mu, mode, &er, NULL);
        }
    }
    cs_linkage_snapshot_destroy(&r.good);
    cs_linkage_modes_destroy(&r.modes);
    cs_newton_destroy(&r.solver);
    cs_free(r.q);
    if (r.mode != mode) cs_free(r.mode);
    rep->seconds = cs_clock_seconds() - t0;
    return st;
}
