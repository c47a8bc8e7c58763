/* `cshell solve`: load a rod scenario, solve every rod, write the result file and
 * optionally a picture (docs/cli.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"

static const char cs_solve_help[] =
    "usage: cshell solve SCENARIO.json -o RESULT.json [options]\n\n"
    "Solve every rod of a cshell.scenario/1 file for its static equilibrium (Newton's\n"
    "method) and write a cshell.result/1 file: deformed shape, material frames, energies,\n"
    "reactions and von Mises stresses (docs/formats.md). One progress line per rod goes\n"
    "to stderr, with its utilization (largest von Mises stress over the yield stress) when its\n"
    "material has a yield stress (\"yield_stress\", or a named material of the library); a\n"
    "warning for every rod above 1.\n\n"
    "options:\n"
    "  -o, --output FILE       result file (required; '-' writes it to stdout)\n"
    "      --png FILE          also draw a PNG picture: rest shape in grey, deformed shape\n"
    "                          coloured by von Mises stress, supports and loads marked, the\n"
    "                          largest displacement labelled (mm), a scale bar\n"
    "      --max-iterations N  Newton iteration limit per rod (overrides the file's solver)\n"
    "      --tolerance T       relative gradient tolerance (overrides the file's solver)\n"
    "      --verbose           print one line per Newton iteration to stderr\n"
    "  -h, --help              show this help\n\n"
    "Output files are written atomically: either the complete new file or nothing.\n\n"
    "exit codes: 0 success, 1 an equilibrium is not stable (outputs written), 2 usage\n"
    "error, 3 invalid scenario, 4 file not readable or writable, 5 not converged\n"
    "(outputs written, with the status), 6 internal error.\n";

typedef struct cs_solve_args {
    const char *scenario, *output, *png;
    cs_scenario_solve_def def;
} cs_solve_args;

enum { CS_OPT_OUTPUT, CS_OPT_PNG, CS_OPT_MAXIT, CS_OPT_TOL, CS_OPT_VERBOSE, CS_OPT_HELP };

static const cs_cli_option cs_solve_options[] = {
    [CS_OPT_OUTPUT] = {"output", 'o', true},
    [CS_OPT_PNG] = {"png", 0, true},
    [CS_OPT_MAXIT] = {"max-iterations", 0, true},
    [CS_OPT_TOL] = {"tolerance", 0, true},
    [CS_OPT_VERBOSE] = {"verbose", 0, false},
    [CS_OPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

/* Apply one option; false after a usage error. */
static bool cs_solve_option(int k, const char *value, cs_solve_args *a)
{
    switch (k) {
    case CS_OPT_OUTPUT: a->output = value; return true;
    case CS_OPT_PNG: a->png = value; return true;
    case CS_OPT_MAXIT:
        return cs_cli_int("solve", "max-iterations", value, 1, 1000000, &a->def.max_iterations);
    case CS_OPT_TOL: return cs_cli_positive("solve", "tolerance", value, &a->def.tolerance);
    case CS_OPT_VERBOSE: a->def.verbose = true; return true;
    }
    return false;
}

/* Parse the command line: CS_EXIT_OK to go on, -1 after --help, else a usage exit code. */
static int cs_solve_parse(int argc, char **argv, cs_solve_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "solve", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, cs_solve_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == CS_OPT_HELP) {
            fputs(cs_solve_help, stdout);
            return -1;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a->scenario) return cs_cli_usage_error("solve", "unexpected argument '%s'", value);
            a->scenario = value;
        } else if (!cs_solve_option(k, value, a)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a->scenario) return cs_cli_usage_error("solve", "missing the scenario file");
    if (!a->output) return cs_cli_usage_error("solve", "missing the result file (-o FILE)");
    const cs_cli_file files[] = {{a->scenario, "scenario", false}, {a->output, "-o", true}, {a->png, "--png", true}};
    return cs_cli_distinct("solve", 3, files) ? CS_EXIT_OK : CS_EXIT_USAGE;
}

/* The scenario being solved, for the progress lines (rods come in definition order). */
typedef struct cs_solve_progress_ctx {
    const cs_scenario_def *def;
    int64_t next;
} cs_solve_progress_ctx;

/* Utilization of a rod: its largest von Mises stress over its material's yield stress (NAN
 * without one). */
static double cs_solve_utilization(const cs_scenario_rod *rod, const cs_scenario_rod_result *res)
{
    return rod->yield_stress > 0 ? res->max_von_mises / rod->yield_stress : NAN;
}

static void cs_solve_progress(void *ctx, const cs_scenario_rod_result *rod)
{
    cs_solve_progress_ctx *c = ctx;
    const cs_newton_report *rep = &rod->report;
    const cs_scenario_rod *def = c && c->next < c->def->nrods ? &c->def->rods[c->next++] : NULL;
    double u = def ? cs_solve_utilization(def, rod) : NAN;
    fprintf(stderr,
            "solve: rod '%s': %s after %d iterations (%s), |g| %.3g, energy %.10g J, "
            "max von Mises %.4g MPa",
            rod->name, cs_status_name(rep->status), rep->iterations,
            rep->stable ? "stable" : "not stable", rep->grad_norm, rod->total_energy,
            rod->max_von_mises * 1e-6);
    if (isfinite(u)) fprintf(stderr, ", utilization %.4g (yield stress %.4g MPa)", u, def->yield_stress * 1e-6);
    fputc('\n', stderr);
}

/* Fail early (before solving) when an output's directory does not take new files. */
static int cs_solve_probe(const char *path)
{
    cs_error err;
    cs_error_clear(&err);
    if (cs_atomic_check(path, &err) == CS_OK) return CS_EXIT_OK;
    cs_cli_error("%s", err.message);
    return cs_cli_exit_code(err.status);
}

static cs_status cs_solve_write(const cs_scenario *s, const cs_scenario_result *r,
                                const cs_solve_args *a, cs_error *err)
{
    cs_status st;
    if (strcmp(a->output, "-") == 0) {
        char *text = cs_scenario_result_json(r, err);
        st = text ? CS_OK : err->status;
        if (text && (puts(text) < 0 || fflush(stdout) != 0))
            st = cs_error_set(err, CS_ERR_IO, "<stdout>: write failed");
        cs_free(text);
    } else {
        st = cs_scenario_result_write(r, a->output, err);
    }
    if (st == CS_OK && a->png) st = cs_scenario_picture_png(cs_scenario_definition(s), r, a->png, NULL, err);
    return st;
}

/* Warnings for rods stressed beyond their yield stress, that did not converge or are not stable;
 * the exit code they imply (the stress does not change it, as in deploy). */
static int cs_solve_verdict(const cs_scenario_def *def, const cs_scenario_result *r, const cs_solve_args *a)
{
    const char *where = strcmp(a->output, "-") ? a->output : "<stdout>";
    int code = CS_EXIT_OK;
    bool any_yield = false;
    for (int64_t i = 0; i < cs_scenario_result_count(r) && i < def->nrods; ++i) {
        const cs_scenario_rod_result *rod = cs_scenario_result_rod(r, i);
        double u = cs_solve_utilization(&def->rods[i], rod);
        any_yield |= isfinite(u);
        if (u > 1)
            cs_cli_error("warning: %s: rod '%s': von Mises stress %.4g times the yield stress (%.4g MPa, yield "
                         "stress %.4g MPa of material '%s')", a->scenario, rod->name, u, rod->max_von_mises * 1e-6,
                         def->rods[i].yield_stress * 1e-6, def->rods[i].material);
    }
    if (!any_yield)
        fprintf(stderr, "solve: %s: no material gives a yield stress: utilization not evaluated\n", a->scenario);
    for (int64_t i = 0; i < cs_scenario_result_count(r); ++i) {
        const cs_scenario_rod_result *rod = cs_scenario_result_rod(r, i);
        if (rod->report.status != CS_OK) {
            cs_cli_error("warning: rod '%s' did not converge (%s after %d iterations); result "
                         "written to %s",
                         rod->name, cs_status_name(rod->report.status), rod->report.iterations,
                         where);
            code = CS_EXIT_NOT_CONVERGED;
        } else if (!rod->report.stable) {
            cs_cli_error("warning: rod '%s': the equilibrium is not stable (a saddle, or a motion "
                         "the supports leave free); result written to %s",
                         rod->name, where);
            if (code == CS_EXIT_OK) code = CS_EXIT_UNSTABLE;
        }
    }
    return code;
}

static int cs_solve_run(const cs_solve_args *a)
{
    cs_error err;
    cs_error_clear(&err);
    int code = strcmp(a->output, "-") ? cs_solve_probe(a->output) : CS_EXIT_OK;
    if (code == CS_EXIT_OK && a->png) code = cs_solve_probe(a->png);
    if (code != CS_EXIT_OK) return code;
    cs_scenario *s = cs_scenario_load(a->scenario, &err);
    cs_scenario_solve_def def = a->def;
    cs_solve_progress_ctx progress = {s ? cs_scenario_definition(s) : NULL, 0};
    def.progress_ctx = &progress;
    cs_scenario_result *r = s ? cs_scenario_solve(cs_scenario_definition(s), &def, &err) : NULL;
    cs_status st = r ? cs_solve_write(s, r, a, &err) : err.status;
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(st);
    } else {
        code = cs_solve_verdict(cs_scenario_definition(s), r, a);
    }
    cs_scenario_result_destroy(&r);
    cs_scenario_destroy(&s);
    return code;
}

int cs_cmd_solve(int argc, char **argv)
{
    cs_solve_args a;
    memset(&a, 0, sizeof a);
    a.def = cs_scenario_solve_def_default();
    a.def.progress = cs_solve_progress;
    int code = cs_solve_parse(argc, argv, &a);
    if (code == -1) return CS_EXIT_OK;
    if (code != CS_EXIT_OK) return code;
    return cs_solve_run(&a);
}
