/* Solving a rod scenario: every rod from its initial state to its equilibrium, and the
 * result (state, frames, energies, reactions, von Mises stress; see include/cshell/scenario.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/scenario.h"
#include "cshell/stress.h"

cs_scenario_def cs_scenario_def_default(void)
{
    cs_scenario_def d;
    memset(&d, 0, sizeof d);
    d.newton = cs_newton_def_default();
    return d;
}

/* A solved rod with the storage behind its public view. */
typedef struct scn_rod_result {
    cs_scenario_rod_result view;
    char *name;
    double *points, *theta, *frames, *von_mises;
    cs_scenario_reaction *reactions;
} scn_rod_result;

struct cs_scenario_result {
    char *scenario;
    int64_t nrods;
    scn_rod_result *rods;
};

cs_scenario_solve_def cs_scenario_solve_def_default(void)
{
    cs_scenario_solve_def d;
    d.max_iterations = 0;
    d.tolerance = 0;
    d.verbose = false;
    d.progress = NULL;
    d.progress_ctx = NULL;
    return d;
}

/* ---------------------------------------------------------------------------------- */
/* Collecting one rod's result */

static void scn_result_rod_free(scn_rod_result *rr)
{
    cs_free(rr->name);
    cs_free(rr->points);
    cs_free(rr->theta);
    cs_free(rr->frames);
    cs_free(rr->von_mises);
    cs_free(rr->reactions);
}

/* Reactions: one force per vertex with a fixed component, one torque per fixed edge angle. */
static cs_status scn_collect_reactions(const cs_scenario_rod *rod, const double *x,
                                          scn_rod_result *rr, cs_error *err)
{
    int64_t nv = rod->nv, ne = rod->ne, nvars = 3 * nv + ne;
    const bool *fixed = cs_rod_problem_fixed(rod->problem);
    double *r = cs_malloc(sizeof(double) * (size_t)nvars);
    rr->reactions = cs_calloc((size_t)(nv + ne), sizeof *rr->reactions);
    if (!r || !rr->reactions) {
        cs_free(r);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory collecting reactions");
    }
    cs_rod_problem_reactions(rod->problem, x, r);
    int64_t n = 0;
    for (int64_t v = 0; v < nv; ++v) {
        if (!fixed[3 * v] && !fixed[3 * v + 1] && !fixed[3 * v + 2]) continue;
        cs_scenario_reaction *re = &rr->reactions[n++];
        re->index = v;
        memcpy(re->value, r + 3 * v, sizeof re->value);
    }
    for (int64_t j = 0; j < ne; ++j) {
        if (!fixed[3 * nv + j]) continue;
        cs_scenario_reaction *re = &rr->reactions[n++];
        re->is_torque = true;
        re->index = j;
        re->value[0] = r[3 * nv + j];
    }
    cs_free(r);
    rr->view.nreactions = n;
    return CS_OK;
}

static cs_status scn_collect_fields(const cs_scenario_rod *rod, const double *x,
                                       scn_rod_result *rr, cs_error *err)
{
    int64_t nv = rod->nv, ne = rod->ne;
    cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)ne);
    rr->points = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    rr->theta = cs_malloc(sizeof(double) * (size_t)ne);
    rr->frames = cs_malloc(sizeof(double) * 9 * (size_t)ne);
    rr->von_mises = cs_malloc(sizeof(double) * (size_t)nv);
    if (!mat || !rr->points || !rr->theta || !rr->frames || !rr->von_mises) {
        cs_free(mat);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory collecting results");
    }
    memcpy(rr->points, x, sizeof(double) * 3 * (size_t)nv);
    memcpy(rr->theta, x + 3 * nv, sizeof(double) * (size_t)ne);
    for (int64_t j = 0; j < ne; ++j) {
        double *f = rr->frames + 9 * j;
        cs_rod_material_frame(rod->rod, x, j, f, f + 3, f + 6);
    }
    for (int64_t j = 0; j < ne; ++j) mat[j] = (cs_stress_material){rod->edge_sections[j], rod->youngs, rod->shear};
    cs_status st = cs_rod_von_mises(rod->rod, x, mat, rr->von_mises, &rr->view.max_von_mises, err);
    cs_free(mat);
    return st;
}

static cs_status scn_collect(const cs_scenario_rod *rod, const double *x,
                                const cs_newton_report *report, scn_rod_result *rr,
                                cs_error *err)
{
    rr->name = cs_malloc(strlen(rod->name) + 1);
    if (!rr->name) return cs_error_set(err, CS_ERR_NOMEM, "out of memory collecting results");
    strcpy(rr->name, rod->name);
    cs_status st = scn_collect_fields(rod, x, rr, err);
    if (st == CS_OK) st = scn_collect_reactions(rod, x, rr, err);
    if (st != CS_OK) return st;
    cs_scenario_rod_result *v = &rr->view;
    v->name = rr->name;
    v->report = *report;
    v->nv = rod->nv;
    v->ne = rod->ne;
    double elastic = cs_rod_energy(rod->rod, x, &v->energy);
    v->external_energy = cs_rod_problem_load_energy(rod->problem, x);
    v->total_energy = elastic + v->external_energy;
    v->points = rr->points;
    v->theta = rr->theta;
    v->frames = rr->frames;
    v->von_mises = rr->von_mises;
    v->reactions = rr->reactions;
    /* checked here, before any output is written: a result that is not finite cannot be written
     * (JSON has no Inf) nor drawn */
    if (!isfinite(v->total_energy) || !cs_all_finite(rr->points, 3 * (size_t)v->nv) ||
        !cs_all_finite(rr->von_mises, (size_t)v->nv) || !isfinite(v->max_von_mises))
        return cs_error_set(err, CS_ERR_NUMERIC,
                            "the solution is not finite (energy %g J, max von Mises %g Pa): the loads or stiffnesses "
                            "exceed what double precision represents",
                            v->total_energy, v->max_von_mises);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Solving */

static cs_newton_def scn_solver_options(const cs_scenario_def *s, const cs_scenario_solve_def *def)
{
    cs_newton_def nd = s->newton;
    if (def->max_iterations > 0) nd.max_iter = def->max_iterations;
    if (def->tolerance > 0) nd.gtol_rel = def->tolerance;
    nd.verbose = nd.verbose || def->verbose;
    return nd;
}

/* Solve one rod from its initial state and collect its result. */
static cs_status scn_solve_rod(const cs_scenario_rod *rod, const cs_newton_def *nd,
                                  scn_rod_result *rr, cs_error *err)
{
    int64_t nvars = cs_rod_nvars(rod->rod);
    double *x = cs_malloc(sizeof(double) * (size_t)nvars);
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    memcpy(x, rod->initial, sizeof(double) * (size_t)nvars);
    cs_newton *newton = NULL;
    cs_newton_report report;
    memset(&report, 0, sizeof report);
    cs_status st = cs_rod_set_state(cs_rod_problem_rod(rod->problem), x, err); /* a solve always starts afresh */
    if (st == CS_OK) {
        cs_model model = cs_rod_problem_model(rod->problem);
        newton = cs_newton_create(&model, cs_rod_problem_fixed(rod->problem), nd, err);
        st = newton ? cs_newton_solve(newton, x, &report, err) : (err ? err->status : CS_ERR_NOMEM);
    }
    cs_newton_destroy(&newton);
    if (st >= CS_OK) st = scn_collect(rod, x, &report, rr, err);
    cs_free(x);
    return st;
}

cs_scenario_result *cs_scenario_solve(const cs_scenario_def *s, const cs_scenario_solve_def *def,
                                      cs_error *err)
{
    if (!s) {
        cs_error_set(err, CS_ERR_INVALID, "no scenario to solve");
        return NULL;
    }
    cs_scenario_solve_def d = def ? *def : cs_scenario_solve_def_default();
    cs_newton_def nd = scn_solver_options(s, &d);
    const char *name = s->name ? s->name : "";
    cs_scenario_result *r = cs_calloc(1, sizeof *r);
    if (r) r->rods = cs_calloc((size_t)s->nrods, sizeof *r->rods);
    if (r && r->rods) r->scenario = cs_malloc(strlen(name) + 1);
    if (!r || !r->rods || !r->scenario) {
        cs_scenario_result_destroy(&r);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    strcpy(r->scenario, name);
    for (int64_t i = 0; i < s->nrods; ++i) {
        r->nrods = i + 1;
        cs_error e;
        cs_error_clear(&e);
        if (scn_solve_rod(&s->rods[i], &nd, &r->rods[i], &e) < CS_OK) {
            cs_error_set(err, e.status, "rod '%s': %s", s->rods[i].name, e.message);
            cs_scenario_result_destroy(&r);
            return NULL;
        }
        if (d.progress) d.progress(d.progress_ctx, &r->rods[i].view);
    }
    return r;
}

void cs_scenario_result_destroy(cs_scenario_result **rp)
{
    if (!rp || !*rp) return;
    cs_scenario_result *r = *rp;
    for (int64_t i = 0; r->rods && i < r->nrods; ++i) scn_result_rod_free(&r->rods[i]);
    cs_free(r->rods);
    cs_free(r->scenario);
    cs_free(r);
    *rp = NULL;
}

const char *cs_scenario_result_name(const cs_scenario_result *r) { return r->scenario; }

int64_t cs_scenario_result_count(const cs_scenario_result *r) { return r->nrods; }

const cs_scenario_rod_result *cs_scenario_result_rod(const cs_scenario_result *r, int64_t i)
{
    return i >= 0 && i < r->nrods ? &r->rods[i].view : NULL;
}

cs_status cs_scenario_result_status(const cs_scenario_result *r)
{
    for (int64_t i = 0; i < r->nrods; ++i)
        if (r->rods[i].view.report.status != CS_OK) return r->rods[i].view.report.status;
    return CS_OK;
}

bool cs_scenario_result_stable(const cs_scenario_result *r)
{
    for (int64_t i = 0; i < r->nrods; ++i)
        if (!r->rods[i].view.report.stable) return false;
    return true;
}
