/* `cshell states`: the distinct stable equilibria of a linkage at one average opening angle
 * (multistability, thesis §3.9 "Multi-Stability", Fig. 3.20; docs/cli.md): the search of
 * cs_linkage_states (cshell/states.h), its progress lines on stdout, and its states written as
 * reloadable linkages with pictures, a summary and the three deployments' branch curves. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/design_format.h"
#include "cshell/linkage_format.h"
#include "cshell/linkage_picture.h"
#include "cshell/states.h"
#include "commands.h"

static const char cs_states_help[] =
    "usage: cshell states LINKAGE.json|DESIGN.json|LINKAGE.obj --angle DEG -o OUTDIR [options]\n\n"
    "Find the distinct stable equilibria of a linkage at the average opening angle DEG: deploy from\n"
    "its start state taking the up side at every critical point, the down side, and the side of\n"
    "lower energy; then push each state so found along its softest modes (both signs) and solve\n"
    "again at the same angle; keep the stable states (lowest eigenvalue of the reduced Hessian\n"
    "> 0) that differ after a rigid alignment of their joints.\n\n"
    "options:\n"
    "  -o, --output DIR    output directory (created): state_N.json, state_N.png, states.json,\n"
    "                      states.md, branch_up.csv, branch_down.csv, branch_free.csv\n"
    "      --angle DEG     the average opening angle, in (0, 180); required\n"
    "      --steps K       output states of each deployment (default: the file's, else 40)\n"
    "      --modes K       softest modes pushed along per state, in [0, 16] (default 4)\n"
    "      --amplitude A   push: A times the joints' xy diagonal, on the joint that moves most\n"
    "                      (default 0.3)\n"
    "      --tolerance T   two states are one when their aligned joints differ by at most T\n"
    "                      times the diagonal (rms; default 1e-6)\n"
    "      --path-angles N push the deployments' states at N of their output angles too, evenly\n"
    "                      spaced, and continue the new states to DEG; in [0, 8] (default 1)\n"
    "      --continuations N  at most N such continuations (default 8)\n"
    "      --section FILE  ElasticRods cross-section JSON (young in MPa) for an OBJ input\n"
    "      --threads N     assemble the gradient and Hessian on N threads, in [1, 64] (default 1;\n"
    "                      the same states and numbers for every N)\n"
    "  -h, --help          show this help\n\n"
    "exit codes: 0 success, 2 usage error, 3 invalid input, 4 file not readable or writable,\n"
    "5 no stable state found (the summary is written), 6 internal error.\n";

typedef struct states_args {
    const char *input, *outdir, *section;
    double angle, amplitude, tolerance;
    int steps, modes, path_angles, continuations;
    int threads; /* assembly threads (cs_linkage_set_threads) */
} states_args;

enum {
    OPT_OUTPUT, OPT_ANGLE, OPT_STEPS, OPT_MODES, OPT_AMPLITUDE, OPT_TOLERANCE, OPT_PATH_ANGLES, OPT_CONTINUATIONS,
    OPT_SECTION, OPT_THREADS, OPT_HELP
};
static const cs_cli_option states_options[] = {
    [OPT_OUTPUT] = {"output", 'o', true},       [OPT_ANGLE] = {"angle", 0, true},
    [OPT_STEPS] = {"steps", 0, true},           [OPT_MODES] = {"modes", 0, true},
    [OPT_AMPLITUDE] = {"amplitude", 0, true},   [OPT_TOLERANCE] = {"tolerance", 0, true},
    [OPT_PATH_ANGLES] = {"path-angles", 0, true}, [OPT_CONTINUATIONS] = {"continuations", 0, true},
    [OPT_SECTION] = {"section", 0, true},       [OPT_THREADS] = {"threads", 0, true},
    [OPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

static bool states_option(int k, const char *v, states_args *a)
{
    switch (k) {
    case OPT_OUTPUT: a->outdir = v; return true;
    case OPT_ANGLE: return cs_cli_number("states", "angle", v, 0, 180, true, &a->angle);
    case OPT_STEPS: return cs_cli_int("states", "steps", v, 1, 100000, &a->steps);
    case OPT_MODES: return cs_cli_int("states", "modes", v, 0, CS_STATES_MAX_MODES, &a->modes);
    case OPT_AMPLITUDE: return cs_cli_positive("states", "amplitude", v, &a->amplitude);
    case OPT_TOLERANCE: return cs_cli_positive("states", "tolerance", v, &a->tolerance);
    case OPT_PATH_ANGLES: return cs_cli_int("states", "path-angles", v, 0, CS_STATES_MAX_PATH, &a->path_angles);
    case OPT_CONTINUATIONS: return cs_cli_int("states", "continuations", v, 0, 1000000, &a->continuations);
    case OPT_SECTION: a->section = v; return true;
    case OPT_THREADS: return cs_cli_int("states", "threads", v, 1, 64, &a->threads);
    }
    return false;
}

typedef struct states_run {
    const states_args *a;
    cs_linkage_file *file;
    cs_linkage *lk;
    double *vm;
    cs_states_result res;
} states_run;

/* The library's progress lines on stdout. */
static void states_log(void *ctx, const char *line)
{
    (void)ctx;
    printf("states: %s\n", line);
}

/* ---- outputs ------------------------------------------------------------------------------ */

static const char *const branch_names[CS_STATES_NRUNS] = {"branch_up.csv", "branch_down.csv", "branch_free.csv"};

static cs_status write_branch(const char *path, const cs_deploy_step *rec, int nrec, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "step,angle_deg,energy,torque,max_von_mises,stable,branch,limit_point,energy_released\n");
    for (int k = 0; k < nrec; ++k)
        cs_atomic_printf(f, err, "%d,%.10g,%.12g,%.12g,%.10g,%s,%d,%s,%.12g\n", k, rec[k].alpha_bar * 180 / CS_PI,
                         rec[k].energy, rec[k].torque, rec[k].max_von_mises,
                         k == 0 ? "" : rec[k].stable ? "true" : "false", rec[k].branch,
                         k == 0 ? "" : rec[k].limit_point ? "true" : "false", rec[k].energy_released);
    return cs_atomic_commit(&f, err);
}

static cs_status write_summary(const states_run *r, const char *json, const char *md, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(json, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.states/1\",\n");
    cs_cli_json_string(f, err, "input", r->a->input);
    cs_atomic_printf(f, err, "  \"angle_deg\": %.17g,\n  \"tolerance\": %.17g,\n  \"states\": [\n", r->a->angle,
                     r->a->tolerance);
    for (int i = 0; i < r->res.nstates; ++i) {
        const cs_stable_state *s = &r->res.states[i];
        cs_atomic_printf(f, err, "    {\"file\": \"state_%d.json\", \"picture\": \"state_%d.png\", ", i + 1, i + 1);
        cs_atomic_printf(f, err, "\"energy\": %.17g, \"max_von_mises\": %.17g, \"lowest_eigenvalue\": %.17g, ",
                         s->energy, s->max_von_mises, s->lowest_eigenvalue);
        cs_atomic_printf(f, err, "\"found_by\": \"%s\", \"found\": %d}%s\n", s->origin, s->found,
                         i + 1 < r->res.nstates ? "," : "");
    }
    cs_atomic_printf(f, err, "  ]\n}\n");
    cs_status st = cs_atomic_commit(&f, err);
    if (st != CS_OK || !(f = cs_atomic_open(md, err))) return st != CS_OK ? st : err->status;
    cs_atomic_printf(f, err, "# Stable states of %s at %.6g deg\n\n", r->a->input, r->a->angle);
    cs_atomic_printf(f, err, "| state | energy (J) | max von Mises (MPa) | lowest eigenvalue (1/s²) | found by | "
                             "found |\n");
    cs_atomic_printf(f, err, "|---|---|---|---|---|---|\n");
    for (int i = 0; i < r->res.nstates; ++i) {
        const cs_stable_state *s = &r->res.states[i];
        cs_atomic_printf(f, err, "| [%d](state_%d.json) | %.10g | %.6g | %.6g | %s | %d |\n", i + 1, i + 1, s->energy,
                         s->max_von_mises * 1e-6, s->lowest_eigenvalue, s->origin, s->found);
    }
    return cs_atomic_commit(&f, err);
}

static cs_status write_outputs(const states_run *r, cs_error *err)
{
    const cs_states_result *res = &r->res;
    char names[2 * CS_STATES_MAX][32];
    const char *list[2 * CS_STATES_MAX + CS_STATES_NRUNS + 3];
    int nl = 0;
    for (int i = 0; i < res->nstates; ++i) {
        snprintf(names[2 * i], sizeof names[0], "state_%d.json", i + 1);
        snprintf(names[2 * i + 1], sizeof names[0], "state_%d.png", i + 1);
        list[nl++] = names[2 * i], list[nl++] = names[2 * i + 1];
    }
    int first_fixed = nl;
    list[nl++] = "states.json", list[nl++] = "states.md";
    for (int i = 0; i < CS_STATES_NRUNS; ++i) list[nl++] = branch_names[i];
    list[nl] = NULL;
    cs_atomic_dir *out = cs_atomic_dir_open(r->a->outdir, list, err);
    if (!out) return err->status;
    cs_status st = CS_OK;
    cs_linkage_deployment dep = {NAN, NAN, res->steps, 0.0};
    for (int i = 0; i < res->nstates && st == CS_OK; ++i) {
        const cs_stable_state *s = &res->states[i];
        cs_linkage_snapshot_restore(s->snapshot, r->lk);
        st = cs_linkage_file_write(r->file, r->lk, &dep, cs_atomic_dir_file(out, 2 * i), err);
        if (st == CS_OK)
            st = cs_linkage_von_mises(r->lk, cs_linkage_state(r->lk), cs_linkage_file_stress(r->file), r->vm, NULL,
                                      err);
        char title[32], sub[160];
        snprintf(title, sizeof title, "state %d", i + 1);
        snprintf(sub, sizeof sub, "average opening angle %.2f deg, energy %.6g J, max von Mises %.4g MPa", r->a->angle,
                 s->energy, s->max_von_mises * 1e-6);
        cs_linkage_picture_def pd = cs_linkage_picture_def_default();
        pd.title = title, pd.subtitle = sub;
        if (st == CS_OK) st = cs_linkage_picture_png(cs_atomic_dir_file(out, 2 * i + 1), r->lk, r->vm, &pd, err);
    }
    if (st == CS_OK)
        st = write_summary(r, cs_atomic_dir_file(out, first_fixed), cs_atomic_dir_file(out, first_fixed + 1), err);
    for (int i = 0; i < CS_STATES_NRUNS && st == CS_OK; ++i)
        st = write_branch(cs_atomic_dir_file(out, first_fixed + 2 + i), res->runs[i], res->nrecords[i], err);
    if (st == CS_OK) st = cs_atomic_dir_commit(&out, err);
    cs_atomic_dir_abort(&out);
    return st;
}

/* ---- the command --------------------------------------------------------------------------- */

static int states_go(states_run *r, cs_error *err)
{
    cs_states_def d = cs_states_def_default();
    d.angle = r->a->angle * CS_PI / 180, d.modes = r->a->modes;
    d.amplitude = r->a->amplitude, d.tolerance = r->a->tolerance;
    d.path_angles = r->a->path_angles, d.continuations = r->a->continuations;
    d.steps = r->a->steps > 0 ? r->a->steps : cs_linkage_file_deployment(r->file).steps;
    d.materials = cs_linkage_file_stress(r->file);
    d.log = states_log;
    if (!(r->vm = cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(r->lk)))) {
        cs_cli_error("out of memory");
        return CS_EXIT_INTERNAL;
    }
    cs_status st = cs_linkage_states(r->lk, &d, &r->res, err);
    if (st == CS_OK) st = write_outputs(r, err);
    if (st != CS_OK) {
        cs_cli_error("%s: %s", r->a->input, err->message);
        return cs_cli_exit_code(st);
    }
    int n = r->res.nstates;
    const cs_states_work *w = &r->res.work;
    printf("states: %lld Newton iterations, %lld factorizations, %.3g s (%.0f%% factorization, %.0f%% assembly, "
           "%.0f%% eigen-solves)\n",
           (long long)w->iterations, (long long)w->factorizations, w->seconds, 100 * w->seconds_factor / w->seconds,
           100 * w->seconds_assembly / w->seconds, 100 * w->seconds_eigen / w->seconds);
    printf("states: %d stable state%s at %.6g deg; outputs in %s\n", n, n == 1 ? "" : "s", r->a->angle, r->a->outdir);
    if (n == 0) {
        cs_cli_error("%s: no stable state found at %.6g deg", r->a->input, r->a->angle);
        return CS_EXIT_NOT_CONVERGED;
    }
    return CS_EXIT_OK;
}

int cs_cmd_states(int argc, char **argv)
{
    const cs_states_def dd = cs_states_def_default();
    states_args a = {NULL, NULL, NULL, NAN, dd.amplitude, dd.tolerance, 0, dd.modes, dd.path_angles, dd.continuations, 1};
    cs_cli_args it;
    cs_cli_args_init(&it, "states", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, states_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == OPT_HELP) {
            fputs(cs_states_help, stdout);
            return CS_EXIT_OK;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a.input) return cs_cli_usage_error("states", "unexpected argument '%s'", value);
            a.input = value;
        } else if (!states_option(k, value, &a)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a.input) return cs_cli_usage_error("states", "missing the linkage file");
    if (!a.outdir) return cs_cli_usage_error("states", "missing the output directory (-o DIR)");
    if (isnan(a.angle)) return cs_cli_usage_error("states", "missing the angle (--angle DEG)");
    bool obj = cs_cli_ends_with(a.input, ".obj");
    if (obj != (a.section != NULL))
        return cs_cli_usage_error("states", obj ? "an OBJ linkage needs its cross-section (--section FILE.json)"
                                                : "'--section' is for OBJ inputs");
    cs_error err;
    cs_error_clear(&err);
    states_run r;
    memset(&r, 0, sizeof r);
    r.a = &a;
    r.file = obj ? cs_linkage_file_from_obj(a.input, a.section, &err) : cs_design_or_linkage_load(a.input, &err);
    int code = CS_EXIT_OK;
    if (!r.file) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    if (!(r.lk = cs_linkage_file_create(r.file, &err)) || cs_linkage_set_threads(r.lk, a.threads, &err) != CS_OK) {
        cs_cli_error("%s: %s", a.input, err.message);
        code = cs_cli_exit_code(err.status);
    }
    /* the outputs' names follow from the states found: the directory is checked before the search */
    if (code == CS_EXIT_OK && cs_atomic_dir_check(a.outdir, &err) != CS_OK) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(err.status);
    }
    if (code == CS_EXIT_OK) code = states_go(&r, &err);
    cs_states_result_free(&r.res);
    cs_free(r.vm);
    cs_linkage_destroy(&r.lk);
    cs_linkage_file_destroy(&r.file);
    return code;
}
