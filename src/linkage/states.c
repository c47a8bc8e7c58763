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
                           .path_angles = 1, .continuations = 8, .materials = NULL, .log = NULL, .log_ctx = NULL};
}

/* The search's working state. */
typedef struct search {
    const cs_states_def *def;
    cs_linkage *lk;
    cs_states_result *res;
    cs_linkage_snapshot *start;
    double *q, *modes, *p;  /* nvars, modes × nvars, the joints of the state considered */
    cs_newton *solver;      /* the pushes' Newton solves (at the angle of the state pushed: ᾱ is fixed) */
    int npath;              /* the path's output steps where it is pushed (path_steps) */
    int path_step[CS_STATES_MAX_PATH];
    cs_linkage_snapshot *path_snap[CS_STATES_NRUNS][CS_STATES_MAX_PATH]; /* each run's state there (NULL: not reached) */
    int run;                /* the deployment under way (for its progress callback) */
    bool nomem;             /* a path state could not be kept */
    cs_deploy_step *cont;   /* the records of a continuation (steps + 1, as a run's: from index 1) */
    int continued;          /* continuations made */
} search;

static const char *const run_names[CS_STATES_NRUNS] = {"the up deployment", "the down deployment",
                                                       "the lower-side deployment"};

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

/* Free the arrays and snapshots of n states. */
static void free_states(cs_stable_state *set, int n)
{
    for (int i = 0; i < n; ++i) {
        cs_linkage_snapshot_destroy(&set[i].snapshot);
        cs_free(set[i].q), cs_free(set[i].joints);
    }
}

/* The accepted state of s->lk, reached by `origin` with branch signature `sig`: added to the set of
 * *n distinct states (the result's, or those at one angle along the path: `what` names them in the
 * log) when stable and not yet in it; *added (when not NULL) its index from 1, else 0. */
static cs_status consider(search *s, cs_stable_state *set, int *n, const char *what, const char *origin,
                          const char *sig, int *added, cs_error *err)
{
    cs_linkage *lk = s->lk;
    cs_states_result *res = s->res;
    if (added) *added = 0;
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
    for (int i = 0; i < *n; ++i) {
        double d = cs_aligned_rms(s->p, set[i].joints, nj) / res->diagonal;
        if (d <= s->def->tolerance) {
            ++set[i].found;
            say(s, "%s: %s %d again (aligned joints %.3g of the diagonal apart)", origin, what, i + 1, d);
            return CS_OK;
        }
    }
    if (*n == CS_STATES_MAX) return CS_OK;
    cs_stable_state *st = &set[*n];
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
    st->index = ++*n;
    st->max_von_mises = NAN;
    snprintf(st->origin, sizeof st->origin, "%s", origin);
    snprintf(st->signature, sizeof st->signature, "%s", sig);
    if (s->def->materials && set == res->states) {
        cs_status vs = cs_linkage_von_mises(lk, q, s->def->materials, NULL, &st->max_von_mises, err);
        if (vs != CS_OK) return vs;
    }
    if (added) *added = *n;
    say(s, "%s: new %s %d, energy %.10g J, lowest eigenvalue %.4g", origin, set == res->states ? "stable state" : what,
        *n, st->energy, lam);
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

/* The output steps where the deployments' states are pushed too ("pushes along the path",
 * header note): path_angles of them evenly spaced between the start and the target, record
 * k = round(j K / (N + 1)), j = 1 .. N, those in [1, K − 1] without repeats (with K = 6 and N = 2:
 * a third and two thirds of the way). */
static void path_steps(search *s)
{
    int K = s->res->steps, N = s->def->path_angles;
    s->npath = 0;
    for (int j = 1; j <= N; ++j) {
        int k = (int)lround((double)j * K / (N + 1));
        if (k >= 1 && k <= K - 1 && (s->npath == 0 || s->path_step[s->npath - 1] != k)) s->path_step[s->npath++] = k;
    }
}

/* Progress callback of the deployments: keep their states at the path's steps. */
static bool keep_path_state(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)nsteps, (void)rec;
    search *s = ctx;
    for (int j = 0; j < s->npath; ++j) {
        if (s->path_step[j] != step + 1) continue;
        cs_linkage_snapshot **slot = &s->path_snap[s->run][j];
        cs_error e;
        if (*slot) cs_linkage_snapshot_save(*slot, s->lk);
        else if (!(*slot = cs_linkage_snapshot_create(s->lk, &e))) return !(s->nomem = true);
    }
    return true;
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
        if (s->npath > 0) def.progress = keep_path_state, def.progress_ctx = s, s->run = i;
        cs_deploy_step *rec = res->runs[i];
        memset(&rec[0], 0, sizeof rec[0]);
        rec[0].alpha_bar = s->q[cs_linkage_average_angle_index(s->lk)];
        rec[0].energy = cs_linkage_energy(s->lk, s->q, &rec[0].terms);
        cs_status st = cs_linkage_deploy(s->lk, s->q, &def, rec + 1, err);
        res->run_status[i] = st;
        count_deployment(&res->work, rec + 1, res->steps);
        if (s->nomem) return cs_error_set(err, CS_ERR_NOMEM, "states: out of memory");
        if (st < 0) return st;
        res->nrecords[i] = 1;
        while (res->nrecords[i] <= res->steps && rec[res->nrecords[i]].status == CS_OK) ++res->nrecords[i];
        if (st == CS_OK) {
            char sig[64];
            run_signature(rec, res->nrecords[i], sig, sizeof sig);
            if ((st = consider(s, res->states, &res->nstates, "state", names[i], sig, NULL, err)) != CS_OK) return st;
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

/* What becomes of a push's converged end state (the accepted state of s->lk). */
typedef cs_status (*push_end)(search *s, void *ctx, const char *origin, const char *sig, cs_error *err);

/* Push the state `from` (named `name` in the log) along its softest modes, both signs, solve by
 * Newton at its angle, and hand every converged end state to `end`. */
static cs_status push_modes(search *s, const cs_stable_state *from, const char *name, push_end end, void *ctx,
                            cs_error *err)
{
    int k = s->def->modes;
    if (k == 0) return CS_OK;
    cs_states_result *res = s->res;
    double vals[CS_STATES_MAX_MODES];
    cs_linkage_snapshot_restore(from->snapshot, s->lk);
    cs_eigen_report er;
    memset(&er, 0, sizeof er);
    cs_error e;
    cs_status es = cs_linkage_lowest_modes(s->lk, NULL, k, vals, s->modes, &er, &e);
    count_eigen(&res->work, &er);
    if (es != CS_OK) {
        say(s, "%s: no modes (%s)", name, e.message);
        return CS_OK;
    }
    cs_status st = CS_OK;
    for (int m = 0; m < k && st == CS_OK; ++m)
        for (int sgn = -1; sgn <= 1 && st == CS_OK; sgn += 2) {
            const double *v = s->modes + (size_t)m * (size_t)res->nvars;
            double vmax = joint_max(s->lk, v);
            if (!(vmax > 0)) continue;
            cs_linkage_snapshot_restore(from->snapshot, s->lk);
            const double *q0 = cs_linkage_state(s->lk);
            double amp = sgn * s->def->amplitude * res->diagonal / vmax;
            for (int64_t j = 0; j < res->nvars; ++j) s->q[j] = q0[j] + amp * v[j];
            cs_newton_report rep;
            memset(&rep, 0, sizeof rep);
            cs_status ns = cs_newton_solve(s->solver, s->q, &rep, &e);
            count_newton(&res->work, &rep);
            char origin[96], sig[64];
            snprintf(origin, sizeof origin, "%s pushed along mode %d %s", name, m + 1, sgn > 0 ? "+" : "-");
            snprintf(sig, sizeof sig, "%.50s/%d%c", from->signature, m + 1, sgn > 0 ? '+' : '-');
            if (ns == CS_ERR_NOMEM) st = cs_error_set(err, ns, "%s", e.message);
            else if (ns != CS_OK) say(s, "%s: %s", origin, cs_status_name(ns));
            else st = end(s, ctx, origin, sig, err);
        }
    return st;
}

/* push_end of the pushes at the target: the end state is considered as a result. */
static cs_status end_at_target(search *s, void *ctx, const char *origin, const char *sig, cs_error *err)
{
    (void)ctx;
    return consider(s, s->res->states, &s->res->nstates, "state", origin, sig, NULL, err);
}

/* From every state the deployments found: push along its softest modes, both signs, and solve at
 * the same angle (the states found so are not pushed again: the search stays bounded). */
static cs_status mode_pushes(search *s, cs_error *err)
{
    cs_states_result *res = s->res;
    cs_status st = CS_OK;
    const int deployed = res->nstates;
    for (int i = 0; i < deployed && st == CS_OK; ++i) {
        char name[32];
        snprintf(name, sizeof name, "state %d", i + 1);
        st = push_modes(s, &res->states[i], name, end_at_target, NULL, err);
    }
    return st;
}

/* The states at one angle along the path: the deployments' (pushed) and those their pushes found. */
typedef struct path_set {
    cs_stable_state st[CS_STATES_MAX];
    int n;
    int step; /* the output step (record index) */
} path_set;

/* push_end of the pushes along the path: a new stable state at the path's angle is continued to
 * the target (a deployment over the remaining output steps, the side of lower energy at its
 * critical points, as `cshell deploy`), within the budget of continuations, and considered there. */
static cs_status end_on_path(search *s, void *ctx, const char *origin, const char *sig, cs_error *err)
{
    path_set *ps = ctx;
    cs_states_result *res = s->res;
    int added;
    cs_status st = consider(s, ps->st, &ps->n, "path state", origin, sig, &added, err);
    if (st != CS_OK || !added) return st;
    if (s->continued == s->def->continuations) {
        say(s, "%s: not continued (the budget of %d continuation%s is spent)", origin, s->def->continuations,
            s->def->continuations == 1 ? "" : "s");
        return CS_OK;
    }
    ++s->continued;
    memcpy(s->q, cs_linkage_state(s->lk), sizeof(double) * (size_t)res->nvars);
    cs_deploy_def def = cs_deploy_def_default();
    def.target_angle = s->def->angle, def.steps = res->steps - ps->step;
    def.materials = s->def->materials;
    st = cs_linkage_deploy(s->lk, s->q, &def, s->cont + 1, err);
    count_deployment(&res->work, s->cont + 1, def.steps);
    if (st < 0) return st;
    char o[96], sg[64];
    snprintf(o, sizeof o, "%.80s, continued", origin);
    int nrec = 1;
    while (nrec <= def.steps && s->cont[nrec].status == CS_OK) ++nrec;
    char tail[32];
    run_signature(s->cont, nrec, tail, sizeof tail);
    snprintf(sg, sizeof sg, "%.48s>%.14s", sig, tail);
    if (st == CS_OK) return consider(s, res->states, &res->nstates, "state", o, sg, NULL, err);
    say(s, "%s: %s (%s)", o, cs_status_name(st), err->message);
    cs_error_clear(err);
    return CS_OK;
}

/* Pushes along the path (header note): at each of the path's steps, the distinct stable states
 * the deployments reached there are pushed along their softest modes; every new stable state
 * found so is continued to the target. */
static cs_status path_pushes(search *s, cs_error *err)
{
    cs_states_result *res = s->res;
    cs_status st = CS_OK;
    path_set *ps = cs_calloc(1, sizeof *ps);
    if (!ps) return cs_error_set(err, CS_ERR_NOMEM, "states: out of memory");
    for (int j = 0; j < s->npath && st == CS_OK; ++j) {
        memset(ps, 0, sizeof *ps);
        ps->step = s->path_step[j];
        for (int i = 0; i < CS_STATES_NRUNS && st == CS_OK; ++i) {
            if (!s->path_snap[i][j]) continue;
            cs_linkage_snapshot_restore(s->path_snap[i][j], s->lk);
            char origin[96], sig[64];
            double deg = cs_linkage_state(s->lk)[cs_linkage_average_angle_index(s->lk)] * 180 / CS_PI;
            snprintf(origin, sizeof origin, "%s at %.6g deg", run_names[i], deg);
            run_signature(res->runs[i], ps->step + 1, sig, sizeof sig);
            st = consider(s, ps->st, &ps->n, "path state", origin, sig, NULL, err);
        }
        const int deployed = ps->n;
        for (int i = 0; i < deployed && st == CS_OK; ++i) {
            char name[48];
            double deg = ps->st[i].q[cs_linkage_average_angle_index(s->lk)] * 180 / CS_PI;
            snprintf(name, sizeof name, "path state %d at %.6g deg", i + 1, deg);
            st = push_modes(s, &ps->st[i], name, end_on_path, ps, err);
        }
        free_states(ps->st, ps->n);
    }
    cs_free(ps);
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
    if (d->path_angles < 0 || d->path_angles > CS_STATES_MAX_PATH)
        return cs_error_set(err, CS_ERR_INVALID, "states: path_angles: %d is not in [0, %d]", d->path_angles,
                            CS_STATES_MAX_PATH);
    if (d->continuations < 0)
        return cs_error_set(err, CS_ERR_INVALID, "states: continuations: %d is not >= 0", d->continuations);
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
    search s;
    memset(&s, 0, sizeof s);
    s.def = def, s.lk = lk, s.res = res;
    path_steps(&s);
    s.q = cs_malloc(sizeof(double) * (size_t)res->nvars);
    s.modes = cs_malloc(sizeof(double) * (size_t)res->nvars * (size_t)(def->modes > 0 ? def->modes : 1));
    s.p = cs_malloc(sizeof(double) * 3 * (size_t)res->njoints);
    s.cont = cs_calloc((size_t)res->steps + 1, sizeof *s.cont);
    bool ok = s.q && s.modes && s.p && s.cont;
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
    if (st == CS_OK && def->modes > 0) {
        /* one solver for every push (the pattern's analysis once): ᾱ is fixed, at the pushed state's value */
        cs_model model = cs_linkage_model(lk);
        cs_newton_def nd = cs_newton_def_default();
        nd.max_iter = 500;
        if (!(s.solver = cs_newton_create(&model, cs_linkage_fixed(lk), &nd, err))) st = err->status;
    }
    if (st == CS_OK && s.solver) st = mode_pushes(&s, err);
    if (st == CS_OK && s.solver) st = path_pushes(&s, err);
    cs_newton_destroy(&s.solver);
    if (s.start) cs_linkage_snapshot_restore(s.start, lk);
    cs_linkage_snapshot_destroy(&s.start);
    for (int i = 0; i < CS_STATES_NRUNS; ++i)
        for (int j = 0; j < s.npath; ++j) cs_linkage_snapshot_destroy(&s.path_snap[i][j]);
    cs_free(s.q), cs_free(s.modes), cs_free(s.p), cs_free(s.cont);
    if (st != CS_OK) cs_states_result_free(res);
    else sort_by_energy(res);
    res->work.seconds = cs_clock_seconds() - t0;
    return st;
}

void cs_states_result_free(cs_states_result *res)
{
    if (!res) return;
    free_states(res->states, res->nstates);
    for (int i = 0; i < CS_STATES_NRUNS; ++i) cs_free(res->runs[i]);
    memset(res, 0, sizeof *res);
}
