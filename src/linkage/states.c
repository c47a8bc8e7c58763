/* The stable states of a linkage at one average opening angle (see include/cshell/states.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cshell/align.h"
#include "cshell/linkage_modes.h"
#include "cshell/states.h"

cs_states_def cs_states_def_default(void)
{
    return (cs_states_def){.angle = NAN, .steps = 40, .modes = 4, .amplitude = 0.3, .tolerance = 1e-6,
                           .materials = NULL, .log = NULL, .log_ctx = NULL};
}

/* The search's working state. */
typedef struct search {
    const cs_states_def *def;
    cs_linkage *lk;
    cs_states_result *res;
    cs_linkage_snapshot *start;
    double *q, *modes, *p; /* nvars, modes × nvars, the joints of the state considered */
} search;

static void say(const search *s, const char *fmt, ...)
{
    if (!s->def->log) return;
    char line[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    s->def->log(s->def->log_ctx, line);
}

static void count_eigen(cs_states_work *w, const cs_eigen_report *rep)
{
    w->factorizations += rep->factorizations, w->seconds_eigen += rep->seconds;
}

static void count_newton(cs_states_work *w, const cs_newton_report *rep)
{
    w->iterations += rep->iterations, w->factorizations += rep->factorizations;
    w->seconds_factor += rep->seconds_factor, w->seconds_assembly += rep->seconds_assembly;
}

static void count_deployment(cs_states_work *w, const cs_deploy_step *rec, int n)
{
    for (int k = 0; k < n; ++k) {
        w->iterations += rec[k].iterations, w->factorizations += rec[k].factorizations;
        w->seconds_factor += rec[k].seconds_factor, w->seconds_assembly += rec[k].seconds_assembly;
    }
}

/* The accepted state of s->lk, reached by `origin` with branch signature `sig`: kept when stable
 * and not yet found. */
static cs_status consider(search *s, const char *origin, const char *sig, cs_error *err)
{
    cs_linkage *lk = s->lk;
    cs_states_result *res = s->res;
    double lam = NAN;
    cs_eigen_report rep;
    memset(&rep, 0, sizeof rep);
    cs_error e;
    cs_status es = cs_linkage_lowest_modes(lk, NULL, 1, &lam, NULL, &rep, &e);
    count_eigen(&res->work, &rep);
    if (es != CS_OK || !(lam > 0)) {
        say(s, "%s: not stable (lowest eigenvalue %.4g)", origin, lam);
        return CS_OK;
    }
    const double *q = cs_linkage_state(lk);
    int64_t nj = res->njoints;
    cs_linkage_joint_positions(lk, q, s->p);
    for (int i = 0; i < res->nstates; ++i) {
        double d = cs_aligned_rms(s->p, res->states[i].joints, nj) / res->diagonal;
        if (d <= s->def->tolerance) {
            ++res->states[i].found;
            say(s, "%s: state %d again (aligned joints %.3g of the diagonal apart)", origin, i + 1, d);
            return CS_OK;
        }
    }
    if (res->nstates == CS_STATES_MAX) return CS_OK;
    cs_stable_state *st = &res->states[res->nstates];
    memset(st, 0, sizeof *st);
    st->q = cs_malloc(sizeof(double) * (size_t)res->nvars);
    st->joints = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    if (!st->q || !st->joints || !(st->snapshot = cs_linkage_snapshot_create(lk, err))) {
        cs_free(st->q), cs_free(st->joints);
        memset(st, 0, sizeof *st);
        return cs_error_set(err, CS_ERR_NOMEM, "states: out of memory");
    }
    memcpy(st->q, q, sizeof(double) * (size_t)res->nvars);
    memcpy(st->joints, s->p, sizeof(double) * 3 * (size_t)nj);
    st->energy = cs_linkage_energy(lk, q, NULL);
    st->lowest_eigenvalue = lam;
    st->found = 1;
    st->index = ++res->nstates;
    st->max_von_mises = NAN;
    snprintf(st->origin, sizeof st->origin, "%s", origin);
    snprintf(st->signature, sizeof st->signature, "%s", sig);
    if (s->def->materials) {
        cs_status vs = cs_linkage_von_mises(lk, q, s->def->materials, NULL, &st->max_von_mises, err);
        if (vs != CS_OK) return vs;
    }
    say(s, "%s: new stable state %d, energy %.10g J, lowest eigenvalue %.4g", origin, res->nstates, st->energy, lam);
    return CS_OK;
}

/* The sides taken at the branch switches of a deployment's records. */
static void run_signature(const cs_deploy_step *rec, int n, char *sig, size_t size)
{
    size_t k = 0;
    for (int i = 1; i < n && k + 1 < size; ++i)
        if (rec[i].branch != 0) sig[k++] = rec[i].branch > 0 ? '+' : '-';
    sig[k] = '\0';
}

/* The three deployments from the start state: up, down and free at every critical point. */
static cs_status deploy_runs(search *s, cs_error *err)
{
    static const char *const names[CS_STATES_NRUNS] = {"deployed, up at every critical point",
                                                       "deployed, down at every critical point",
                                                       "deployed, the lower side at every critical point"};
    cs_states_result *res = s->res;
    for (int i = 0; i < CS_STATES_NRUNS; ++i) {
        cs_linkage_snapshot_restore(s->start, s->lk);
        memcpy(s->q, cs_linkage_state(s->lk), sizeof(double) * (size_t)res->nvars);
        cs_deploy_def def = cs_deploy_def_default();
        def.target_angle = s->def->angle, def.steps = res->steps;
        def.perturbation = i == 0 ? 1.0 : i == 1 ? -1.0 : 0.0;
        def.materials = s->def->materials;
        cs_deploy_step *rec = res->runs[i];
        memset(&rec[0], 0, sizeof rec[0]);
        rec[0].alpha_bar = s->q[cs_linkage_average_angle_index(s->lk)];
        rec[0].energy = cs_linkage_energy(s->lk, s->q, &rec[0].terms);
        cs_status st = cs_linkage_deploy(s->lk, s->q, &def, rec + 1, err);
        res->run_status[i] = st;
        count_deployment(&res->work, rec + 1, res->steps);
        if (st < 0) return st;
        res->nrecords[i] = 1;
        while (res->nrecords[i] <= res->steps && rec[res->nrecords[i]].status == CS_OK) ++res->nrecords[i];
        if (st == CS_OK) {
            char sig[64];
            run_signature(rec, res->nrecords[i], sig, sizeof sig);
            if ((st = consider(s, names[i], sig, err)) != CS_OK) return st;
        } else {
            say(s, "%s: %s (%s)", names[i], cs_status_name(st), err->message);
        }
        cs_error_clear(err);
    }
    return CS_OK;
}

/* Largest position component of mode v over the joints. */
static double joint_max(const cs_linkage *lk, const double *v)
{
    double vmax = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) vmax = fmax(vmax, fabs(v[cs_linkage_joint_var(lk, j) + c]));
    return vmax;
}

/* From every state the deployments found: push along its softest modes, both signs, and solve at
 * the same angle (the states found so are not pushed again: the search stays bounded). */
static cs_status mode_pushes(search *s, cs_error *err)
{
    int k = s->def->modes;
    if (k == 0) return CS_OK;
    cs_states_result *res = s->res;
    cs_model model = cs_linkage_model(s->lk);
    cs_newton_def nd = cs_newton_def_default();
    nd.max_iter = 500;
    cs_newton *solver = cs_newton_create(&model, cs_linkage_fixed(s->lk), &nd, err);
    if (!solver) return err->status;
    cs_status st = CS_OK;
    double vals[CS_STATES_MAX_MODES];
    const int deployed = res->nstates;
    for (int i = 0; i < deployed && st == CS_OK; ++i) {
        cs_linkage_snapshot_restore(res->states[i].snapshot, s->lk);
        cs_eigen_report er;
        memset(&er, 0, sizeof er);
        cs_error e;
        cs_status es = cs_linkage_lowest_modes(s->lk, NULL, k, vals, s->modes, &er, &e);
        count_eigen(&res->work, &er);
        if (es != CS_OK) {
            say(s, "state %d: no modes (%s)", i + 1, e.message);
            continue;
        }
        for (int m = 0; m < k && st == CS_OK; ++m)
            for (int sgn = -1; sgn <= 1 && st == CS_OK; sgn += 2) {
                const double *v = s->modes + (size_t)m * (size_t)res->nvars;
                double vmax = joint_max(s->lk, v);
                if (!(vmax > 0)) continue;
                cs_linkage_snapshot_restore(res->states[i].snapshot, s->lk);
                const double *q0 = cs_linkage_state(s->lk);
                double amp = sgn * s->def->amplitude * res->diagonal / vmax;
                for (int64_t j = 0; j < res->nvars; ++j) s->q[j] = q0[j] + amp * v[j];
                cs_newton_report rep;
                memset(&rep, 0, sizeof rep);
                cs_status ns = cs_newton_solve(solver, s->q, &rep, &e);
                count_newton(&res->work, &rep);
                char origin[96], sig[64];
                snprintf(origin, sizeof origin, "state %d pushed along mode %d %s", i + 1, m + 1, sgn > 0 ? "+" : "-");
                snprintf(sig, sizeof sig, "%s/%d%c", res->states[i].signature, m + 1, sgn > 0 ? '+' : '-');
                if (ns == CS_ERR_NOMEM) st = cs_error_set(err, ns, "%s", e.message);
                else if (ns != CS_OK) say(s, "%s: %s", origin, cs_status_name(ns));
                else st = consider(s, origin, sig, err);
            }
    }
    cs_newton_destroy(&solver);
    return st;
}

static cs_status check_def(const cs_linkage *lk, const cs_states_def *d, cs_error *err)
{
    if (!(d->angle > 0 && d->angle < CS_PI))
        return cs_error_set(err, CS_ERR_INVALID, "states: angle: %.17g rad is not in (0, pi)", d->angle);
    if (d->steps < 1) return cs_error_set(err, CS_ERR_INVALID, "states: steps: %d is not >= 1", d->steps);
    if (d->modes < 0 || d->modes > CS_STATES_MAX_MODES)
        return cs_error_set(err, CS_ERR_INVALID, "states: modes: %d is not in [0, %d]", d->modes, CS_STATES_MAX_MODES);
    if (!(d->amplitude > 0 && isfinite(d->amplitude)))
        return cs_error_set(err, CS_ERR_INVALID, "states: amplitude: %.17g is not a positive number", d->amplitude);
    if (!(d->tolerance > 0 && isfinite(d->tolerance)))
        return cs_error_set(err, CS_ERR_INVALID, "states: tolerance: %.17g is not a positive number", d->tolerance);
    if (cs_linkage_average_angle_index(lk) < 0)
        return cs_error_set(err, CS_ERR_INVALID, "states: the linkage is not in average-angle mode");
    return CS_OK;
}

/* Stable insertion sort of the states by energy. */
static void sort_by_energy(cs_states_result *res)
{
    for (int i = 1; i < res->nstates; ++i)
        for (int j = i; j > 0 && res->states[j].energy < res->states[j - 1].energy; --j) {
            cs_stable_state t = res->states[j];
            res->states[j] = res->states[j - 1], res->states[j - 1] = t;
        }
}

cs_status cs_linkage_states(cs_linkage *lk, const cs_states_def *def, cs_states_result *res, cs_error *err)
{
    CS_ASSERT(lk && def && res);
    memset(res, 0, sizeof *res);
    double t0 = cs_clock_seconds();
    cs_status st = check_def(lk, def, err);
    if (st != CS_OK) return st;
    res->nvars = cs_linkage_nvars(lk), res->njoints = cs_linkage_njoints(lk), res->steps = def->steps;
    search s = {def, lk, res, NULL, NULL, NULL, NULL};
    s.q = cs_malloc(sizeof(double) * (size_t)res->nvars);
    s.modes = cs_malloc(sizeof(double) * (size_t)res->nvars * (size_t)(def->modes > 0 ? def->modes : 1));
    s.p = cs_malloc(sizeof(double) * 3 * (size_t)res->njoints);
    bool ok = s.q && s.modes && s.p;
    for (int i = 0; i < CS_STATES_NRUNS; ++i) ok = (res->runs[i] = cs_calloc((size_t)res->steps + 1, sizeof *res->runs[i])) && ok;
    if (!ok) st = cs_error_set(err, CS_ERR_NOMEM, "states: out of memory");
    if (st == CS_OK && !(s.start = cs_linkage_snapshot_create(lk, err))) st = err->status;
    if (st == CS_OK) {
        const double *q0 = cs_linkage_state(lk);
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (int64_t j = 0; j < res->njoints; ++j)
            for (int c = 0; c < 2; ++c) {
                double v = q0[cs_linkage_joint_var(lk, j) + c];
                lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
            }
        res->diagonal = hypot(hi[0] - lo[0], hi[1] - lo[1]);
        if (!(res->diagonal > 0)) res->diagonal = 1.0;
        st = deploy_runs(&s, err);
    }
    if (st == CS_OK) st = mode_pushes(&s, err);
    if (s.start) cs_linkage_snapshot_restore(s.start, lk);
    cs_linkage_snapshot_destroy(&s.start);
    cs_free(s.q), cs_free(s.modes), cs_free(s.p);
    if (st != CS_OK) cs_states_result_free(res);
    else sort_by_energy(res);
    res->work.seconds = cs_clock_seconds() - t0;
    return st;
}

void cs_states_result_free(cs_states_result *res)
{
    if (!res) return;
    for (int i = 0; i < res->nstates; ++i) {
        cs_linkage_snapshot_destroy(&res->states[i].snapshot);
        cs_free(res->states[i].q), cs_free(res->states[i].joints);
    }
    for (int i = 0; i < CS_STATES_NRUNS; ++i) cs_free(res->runs[i]);
    memset(res, 0, sizeof *res);
}
