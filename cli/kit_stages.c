/* The two stages of `cshell kit` for designs of any structure family (thesis §5.7; cli/kit_stages.h,
 * docs/kit.md "Kit optimization"). */
#include "kit_stages.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static bool on_row(void *ctx, const cs_kit_opt_row *row)
{
    cs_cli_kit_stages *k = ctx;
    bool round = row->stage == 1 && k->nrows > 0 && k->rows[k->nrows - 1].stage == 1 &&
                 row->weight != k->rows[k->nrows - 1].weight;
    if (k->procs->rank == 0 && round) fprintf(stderr, "kit: stage 1: projection weight %.6g\n", row->weight);
    if (k->procs->rank == 0)
        fprintf(stderr, "kit: stage %d iteration %lld: J %.6g (F %.6g, P %.4g), step %.3g, %lld evaluations, %lld reassigned, "
            "%.1f s\n", row->stage, (long long)row->iteration, row->J, row->F, row->P, row->step,
            (long long)row->evaluations, (long long)row->reassigned, row->seconds);
    if (k->nrows == k->cap) {
        int64_t cap = k->cap ? 2 * k->cap : 64;
        cs_kit_opt_row *r = cs_realloc(k->rows, sizeof *r * (size_t)cap);
        if (!r) return true; /* the history stops growing; the run goes on */
        k->rows = r, k->cap = cap;
    }
    k->rows[k->nrows++] = *row;
    return true;
}

/* Measure every design at q̃ (the stages' tracked equilibria) into ev[at]. */
static cs_status measure(cs_cli_kit_stages *k, const double *q, int at, cs_error *err)
{
    cs_kit_preserve_eval ev[CS_CLI_KIT_MAX_DESIGNS];
    bool have[CS_CLI_KIT_MAX_DESIGNS];
    cs_status st = cs_kit_opt_measure(k->o, q, ev, have, err);
    for (int i = 0; i < k->ndesigns && st == CS_OK; ++i) k->ev[i][at] = ev[i], k->have[i][at] = have[i];
    return st;
}

static void stage_line(const cs_cli_kit_stages *k, int stage)
{
    const cs_opt_report *r = &k->rep[stage - 1];
    if (k->procs->rank != 0) return;
    fprintf(stderr, "kit: stage %d: %s after %lld iterations (%lld evaluations, %lld failed), J %.6g, %.1f s\n", stage,
            cs_opt_status_name(r->status), (long long)r->iterations, (long long)r->evaluations,
            (long long)r->failed_evaluations, r->f, r->seconds);
}

cs_status cs_cli_kit_stages_run(cs_cli_kit_stages *k, double *qt, double *qk, double *P, cs_error *err)
{
    cs_kit_opt_def od = cs_kit_opt_def_default();
    od.on_iteration = on_row, od.ctx = k;
    cs_cli_mpi_parallel(k->procs, &od.parallel);
    od.parallel.threads = k->threads, od.parallel.own_designs = k->own_designs;
    od.weight_rounds = k->weight_rounds, od.weight_growth = k->weight_growth, od.snap_steps = k->snap_steps;
    k->o = cs_kit_opt_create_designs(k->ndesigns, k->designs, k->pr, qt, &od, err);
    if (!k->o) return err->status;
    k->P0 = k->P1 = *P;
    cs_status st;
    if (k->iterations[0] > 0) {
        k->stage_status[0] = k->kit ? cs_kit_project(k->o, k->pr, qt, qk, k->iterations[0], &k->rep[0], err)
                                    : cs_kit_opt_stage1(k->o, qt, k->iterations[0], &k->rep[0], err);
        if (k->stage_status[0] < CS_OK) return k->stage_status[0];
        stage_line(k, 1);
        if ((st = cs_kit_projection_fixed(k->pr, qt, &k->P1, NULL, err)) != CS_OK) return st;
        if ((st = measure(k, qt, CS_CLI_KIT_AT_STAGE1, err)) != CS_OK) return st;
    }
    int64_t nval = cs_kit_projection_nvalues(k->pr);
    double *v = cs_malloc(sizeof(double) * (size_t)(nval + 1));
    if (!v) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_kit_projection_values(k->pr, v);
    cs_kit_projection_apply(k->pr, qt, qk);
    if ((st = measure(k, qk, CS_CLI_KIT_AT_PROJECTED, err)) != CS_OK) {
        cs_free(v);
        return st;
    }
    if (k->iterations[1] > 0) {
        k->stage_status[1] = cs_kit_opt_stage2(k->o, v, k->iterations[1], &k->rep[1], err);
        if (k->stage_status[1] >= CS_OK) stage_line(k, 2);
    }
    cs_free(v);
    if (k->stage_status[1] < CS_OK) return k->stage_status[1];
    *P = k->P1;
    cs_kit_projection_apply(k->pr, qt, qk);
    if (k->kit) /* the kit's parts: the projected state is the final one */
        for (int i = 0; i < k->ndesigns; ++i)
            k->ev[i][CS_CLI_KIT_AT_KIT] = k->ev[i][CS_CLI_KIT_AT_PROJECTED],
            k->have[i][CS_CLI_KIT_AT_KIT] = k->have[i][CS_CLI_KIT_AT_PROJECTED];
    else if ((st = measure(k, qk, CS_CLI_KIT_AT_KIT, err)) != CS_OK)
        return st;
    for (int i = 0; i < k->ndesigns && st == CS_OK; ++i) st = k->designs[i].family->restore(k->designs[i].self, err);
    return st;
}

void cs_cli_kit_eval_pack(const cs_kit_preserve_eval *e, double *v)
{
    v[0] = e->F, v[1] = e->energy_term, v[2] = e->target_term, v[3] = e->rest_energy, v[4] = e->energy;
    v[5] = e->deviation, v[6] = e->newton_iterations;
}

cs_kit_preserve_eval cs_cli_kit_eval_unpack(const double *v)
{
    return (cs_kit_preserve_eval){.F = v[0], .energy_term = v[1], .target_term = v[2], .rest_energy = v[3],
                                  .energy = v[4], .deviation = v[5], .newton_iterations = (int)v[6]};
}

void cs_cli_kit_stages_free(cs_cli_kit_stages *s)
{
    cs_kit_opt_destroy(&s->o);
    cs_free(s->rows);
    s->rows = NULL, s->nrows = s->cap = 0;
}

/* One measured state of a design in report.json. */
static void json_eval(cs_atomic_file *f, cs_error *err, const char *key, const cs_kit_preserve_eval *e, bool have,
                      bool comma)
{
    if (!have) {
        cs_atomic_printf(f, err, "      \"%s\": null%s\n", key, comma ? "," : "");
        return;
    }
    cs_atomic_printf(f, err, "      \"%s\": {\"F\": %.17g, \"energy_term\": %.17g, \"target_term\": %.17g, "
                             "\"rest_energy\": %.17g, \"energy\": %.17g, \"rms_deviation\": %.17g}%s\n", key, e->F,
                     e->energy_term, e->target_term, e->rest_energy, e->energy, e->deviation, comma ? "," : "");
}

static void json_stage(cs_atomic_file *f, cs_error *err, const cs_cli_kit_stages *k, int stage)
{
    const cs_opt_report *r = &k->rep[stage - 1];
    if (k->iterations[stage - 1] == 0) {
        cs_atomic_printf(f, err, "  \"stage%d\": null,\n", stage);
        return;
    }
    char objective[32] = "null"; /* (a stage whose start could not be evaluated has none) */
    if (isfinite(r->f)) snprintf(objective, sizeof objective, "%.17g", r->f);
    cs_atomic_printf(f, err, "  \"stage%d\": {\"status\": \"%s\", \"iterations\": %lld, \"evaluations\": %lld, "
                             "\"failed_evaluations\": %lld, \"objective\": %s, \"seconds\": %.6g},\n", stage,
                     cs_opt_status_name(r->status), (long long)r->iterations, (long long)r->evaluations,
                     (long long)r->failed_evaluations, objective, r->seconds);
}

cs_status cs_cli_kit_write_report(const cs_cli_kit_stages *k, const char *path, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.kit-report/1\",\n");
    cs_atomic_printf(f, err, "  \"weights\": {\"target\": %.17g, \"projection\": %.17g, \"projection_rounds\": %d, "
                             "\"projection_growth\": %.17g},\n", k->w_target, k->w_projection, k->weight_rounds,
                     k->weight_growth);
    cs_atomic_printf(f, err, "  \"snap_steps\": %d,\n", k->snap_steps);
    if (k->kit) cs_cli_kit_json_path(f, err, "  ", "kit", k->kit);
    cs_atomic_printf(f, err, "  \"projection_energy\": {\"start\": %.17g, \"stage1\": %.17g},\n", k->P0, k->P1);
    json_stage(f, err, k, 1);
    json_stage(f, err, k, 2);
    cs_atomic_printf(f, err, "  \"designs\": [\n");
    for (int i = 0; i < k->ndesigns; ++i) {
        cs_atomic_printf(f, err, "    {\n");
        cs_cli_kit_json_file(f, err, k->inputs[i]);
        if (k->structure) cs_atomic_printf(f, err, "      \"structure\": \"%s\",\n", k->structure);
        cs_atomic_printf(f, err, "      \"energy0\": %.17g,\n      \"length_scale\": %.17g,\n", k->energy0[i],
                         k->length[i]);
        json_eval(f, err, "initial", &k->ev[i][CS_CLI_KIT_AT_START], k->have[i][CS_CLI_KIT_AT_START], true);
        json_eval(f, err, "stage1", &k->ev[i][CS_CLI_KIT_AT_STAGE1], k->have[i][CS_CLI_KIT_AT_STAGE1], true);
        json_eval(f, err, "projected", &k->ev[i][CS_CLI_KIT_AT_PROJECTED], k->have[i][CS_CLI_KIT_AT_PROJECTED], true);
        json_eval(f, err, "final", &k->ev[i][CS_CLI_KIT_AT_KIT], k->have[i][CS_CLI_KIT_AT_KIT], false);
        cs_atomic_printf(f, err, "    }%s\n", i + 1 < k->ndesigns ? "," : "");
    }
    cs_atomic_printf(f, err, "  ]\n}\n");
    return cs_atomic_commit(&f, err);
}

cs_status cs_cli_kit_write_history(const cs_cli_kit_stages *k, const char *path, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "stage,iteration,J,F,P,step,evaluations,reassigned,seconds,weight\n");
    for (int64_t i = 0; i < k->nrows; ++i) {
        const cs_kit_opt_row *r = &k->rows[i];
        cs_atomic_printf(f, err, "%d,%lld,%.17g,%.17g,%.17g,%.17g,%lld,%lld,%.6g,%.17g\n", r->stage,
                         (long long)r->iteration, r->J, r->F, r->P, r->step, (long long)r->evaluations,
                         (long long)r->reassigned, r->seconds, r->weight);
    }
    return cs_atomic_commit(&f, err);
}
