/* `cshell analyze`: structural analysis of a deployed C-shell (the prototypes of thesis §3.8 are
 * held by fastened joints; §5.9 names external loads in the equilibrium): the equilibrium under the
 * loads and supports of a cshell.loads/1 file, displacements, support reactions, von Mises
 * stress and utilization, optionally the critical load factor of a load ramp and the most
 * compliant vibration modes (docs/cli.md, docs/analysis.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "analyze_report.h"
#include "commands.h"

static const char cs_analyze_help[] =
    "usage: cshell analyze DEPLOYED.json --load LOADS.json -o OUTDIR [options]\n\n"
    "Structural analysis of a deployed C-shell (a cshell.linkage/1 file with a saved state, as\n"
    "written by 'cshell deploy' or 'cshell optimize'): the equilibrium under the loads and\n"
    "supports of LOADS.json (cshell.loads/1), its displacements, the support reactions, the von\n"
    "Mises stress and the utilization (stress / yield stress) of every rod.\n\n"
    "options:\n"
    "  -l, --load FILE     the loads and supports (cshell.loads/1; required)\n"
    "  -o, --output DIR    output directory (created): report.json, report.md, loaded.json,\n"
    "                      displacement.png, utilization.png [, buckling.png] [, mode_K.obj,\n"
    "                      mode_K.png]\n"
    "      --ramp          scale the loads by a factor from 0 up until the lowest eigenvalue of\n"
    "                      the reduced Hessian crosses zero (bisected) or the stress reaches the\n"
    "                      smallest yield stress: the critical load factor and buckling.png\n"
    "      --ramp-max F    the largest load factor of the ramp (default 100)\n"
    "      --modes K       the K most compliant vibration modes of the loaded state\n"
    "                      (frequencies in Hz; needs a density), mode_1.obj ... and pictures\n"
    "      --verbose       print one line per Newton iteration to stderr\n"
    "  -h, --help          show this help\n\n"
    "Without supports in the load file, the linkage's pinned joint is clamped.\n\n"
    "exit codes: 0 success (also with utilization above 1: a warning), 1 the loaded equilibrium\n"
    "is not stable (outputs written), 2 usage error, 3 invalid input, 4 file not readable or\n"
    "writable, 5 the equilibrium did not converge (outputs written), 6 internal error.\n";

enum { CS_OPT_LOAD, CS_OPT_OUTPUT, CS_OPT_RAMP, CS_OPT_RAMP_MAX, CS_OPT_MODES, CS_OPT_VERBOSE, CS_OPT_HELP };

static const cs_cli_option cs_analyze_options[] = {
    [CS_OPT_LOAD] = {"load", 'l', true},         [CS_OPT_OUTPUT] = {"output", 'o', true},
    [CS_OPT_RAMP] = {"ramp", 0, false},          [CS_OPT_RAMP_MAX] = {"ramp-max", 0, true},
    [CS_OPT_MODES] = {"modes", 0, true},         [CS_OPT_VERBOSE] = {"verbose", 0, false},
    [CS_OPT_HELP] = {"help", 'h', false},        {NULL, 0, false},
};

typedef struct cs_analyze_args {
    const char *input, *loads, *outdir;
    bool ramp, verbose;
    double ramp_max;
    int modes;
} cs_analyze_args;

static int cs_analyze_parse(int argc, char **argv, cs_analyze_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "analyze", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, cs_analyze_options, &value)) != CS_CLI_END) {
        bool ok = true;
        switch (k) {
        case CS_CLI_BAD: return CS_EXIT_USAGE;
        case CS_OPT_HELP: fputs(cs_analyze_help, stdout); return -1;
        case CS_CLI_POSITIONAL:
            if (a->input) return cs_cli_usage_error("analyze", "unexpected argument '%s'", value);
            a->input = value;
            break;
        case CS_OPT_LOAD: a->loads = value; break;
        case CS_OPT_OUTPUT: a->outdir = value; break;
        case CS_OPT_RAMP: a->ramp = true; break;
        case CS_OPT_RAMP_MAX: ok = cs_cli_positive("analyze", "ramp-max", value, &a->ramp_max); break;
        case CS_OPT_MODES: ok = cs_cli_int("analyze", "modes", value, 1, 100, &a->modes); break;
        case CS_OPT_VERBOSE: a->verbose = true; break;
        }
        if (!ok) return CS_EXIT_USAGE;
    }
    if (!a->input) return cs_cli_usage_error("analyze", "missing the deployed linkage file");
    if (!a->loads) return cs_cli_usage_error("analyze", "missing the load file (--load LOADS.json)");
    if (!a->outdir) return cs_cli_usage_error("analyze", "missing the output directory (-o DIR)");
    cs_cli_file files[3] = {{a->input, "linkage", false}, {a->loads, "loads", false}, {a->outdir, "-o", true}};
    if (!cs_cli_distinct("analyze", 3, files)) return CS_EXIT_USAGE;
    return CS_EXIT_OK;
}

/* ---------------------------------------------------------------------------------- */

/* Outputs: the fixed ones, buckling.png with --ramp, mode_K.obj and mode_K.png per mode. */
enum { CS_OUT_JSON, CS_OUT_MD, CS_OUT_LOADED, CS_OUT_DISP, CS_OUT_UTIL, CS_OUT_FIXED };

typedef struct cs_analyze_run {
    const cs_analyze_args *a;
    cs_linkage_file *file;
    cs_loads_file *loads;
    cs_linkage *lk;
    cs_atomic_dir *out;
    char **names;            /* the output names (NULL-terminated) */
    int out_buckling, out_mode0;
    cs_linkage_snapshot *loaded;
    cs_analysis_result res;  /* the supports, mask and deployed state (ghost, q0) included */
} cs_analyze_run;

static void cs_analyze_free(cs_analyze_run *r)
{
    cs_atomic_dir_abort(&r->out);
    for (int k = 0; r->names && r->names[k]; ++k) cs_free(r->names[k]);
    cs_free(r->names);
    cs_linkage_snapshot_destroy(&r->loaded);
    cs_analysis_result_free(&r->res);
    cs_linkage_destroy(&r->lk);
    cs_loads_file_destroy(&r->loads);
    cs_linkage_file_destroy(&r->file);
}

static bool cs_analyze_names(cs_analyze_run *r)
{
    static const char *const fixed[CS_OUT_FIXED] = {"report.json", "report.md", "loaded.json", "displacement.png",
                                                    "utilization.png"};
    int n = CS_OUT_FIXED + (r->a->ramp ? 1 : 0) + 2 * r->a->modes;
    if (!(r->names = cs_calloc((size_t)n + 1, sizeof *r->names))) return false;
    int k = 0;
    for (; k < CS_OUT_FIXED; ++k)
        if (!(r->names[k] = cs_strdup(fixed[k]))) return false;
    if (r->a->ramp) {
        r->out_buckling = k;
        if (!(r->names[k++] = cs_strdup("buckling.png"))) return false;
    }
    r->out_mode0 = k;
    for (int m = 1; m <= r->a->modes; ++m) {
        char buf[32];
        for (int e = 0; e < 2; ++e) {
            snprintf(buf, sizeof buf, "mode_%d.%s", m, e ? "png" : "obj");
            if (!(r->names[k++] = cs_strdup(buf))) return false;
        }
    }
    return true;
}

/* The loaded equilibrium (λ = 1) under the load file's loads and supports, from the deployed state. */
static cs_status cs_analyze_solve(cs_analyze_run *r, cs_error *err)
{
    cs_status st = cs_loads_file_check(r->loads, r->lk, err);
    if (st != CS_OK) return st;
    cs_analysis_def d = cs_analysis_def_default();
    d.loads = cs_loads_file_loads(r->loads);
    d.supports = cs_loads_file_supports(r->loads, &d.nsupports);
    d.hold = cs_loads_file_hold(r->loads);
    d.materials = cs_linkage_file_stress(r->file);
    d.yield_stress = cs_linkage_file_yield_stress(r->file);
    d.newton.verbose = r->a->verbose;
    st = cs_linkage_analyze(r->lk, &d, &r->res, err);
    if (st < 0 && !r->res.solved) { /* the setup: the loads or supports of the file */
        char msg[CS_ERROR_MSG_LEN];
        snprintf(msg, sizeof msg, "%s", err->message);
        cs_error_set(err, st, "%s: %s", r->a->loads, msg);
    }
    if (r->res.default_supports)
        fprintf(stderr, "analyze: no supports in %s: joint %lld (the linkage's pin) clamped\n", r->a->loads,
                (long long)r->res.supports[0].joint);
    return st;
}

/* lk's accepted state displaced along v (nvars) by amplitude a, accepted; the state before stays in snap. */
static cs_status cs_analyze_displace(cs_linkage *lk, const double *v, double a, cs_error *err)
{
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    if (!q) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t i = 0; i < n; ++i) q[i] = cs_linkage_state(lk)[i] + a * v[i];
    cs_status st = cs_linkage_set_state(lk, q, err);
    cs_free(q);
    return st;
}

/* The picture (and the OBJ when obj is not NULL) of the state displaced along mode v, coloured by
 * the vertex motion, over the ghost of the undisplaced state. */
static cs_status cs_analyze_mode_outputs(cs_analyze_run *r, const double *v, const char *png, const char *obj,
                                         const char *title, const char *subtitle, cs_error *err)
{
    cs_linkage *lk = r->lk;
    int64_t ns = cs_linkage_nsegments(lk), total = 0, nvm = cs_linkage_von_mises_count(lk);
    for (int64_t s = 0; s < ns; ++s) total += cs_rod_nvars(cs_linkage_segment_rod(lk, s));
    double *base = cs_malloc(sizeof(double) * (size_t)total), *motion = cs_malloc(sizeof(double) * (size_t)nvm);
    cs_linkage_snapshot *snap = cs_linkage_snapshot_create(lk, err);
    cs_status st = base && motion && snap ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t s = 0, o = 0; s < ns && st == CS_OK; o += cs_rod_nvars(cs_linkage_segment_rod(lk, s)), ++s)
        memcpy(base + o, cs_linkage_segment_state(lk, s), sizeof(double) * (size_t)cs_rod_nvars(cs_linkage_segment_rod(lk, s)));
    double amp = st == CS_OK ? cs_analysis_mode_amplitude(lk, v) : 0;
    if (st == CS_OK) st = cs_analyze_displace(lk, v, amp, err);
    if (st == CS_OK) {
        cs_linkage_vertex_motion(lk, base, motion);
        cs_linkage_picture_def d = cs_linkage_picture_def_default();
        d.title = title, d.subtitle = subtitle, d.ghost = base;
        d.scalar_label = "motion in the mode picture (mm)", d.scalar_unit = 1e-3, d.scalar_floor = 1e-9;
        st = cs_linkage_picture_png(png, lk, motion, &d, err);
    }
    if (st == CS_OK && obj) st = cs_export_linkage_mesh(obj, lk, NULL, cs_linkage_file_section(r->file), motion, err);
    if (snap) cs_linkage_snapshot_restore(snap, lk);
    cs_linkage_snapshot_destroy(&snap);
    cs_free(base), cs_free(motion);
    return st;
}

static cs_status cs_analyze_modes(cs_analyze_run *r, cs_error *err)
{
    int K = r->a->modes;
    int64_t n = cs_linkage_nvars(r->lk);
    cs_analysis_result *res = &r->res;
    res->nmodes = K;
    res->mode_hz = cs_calloc((size_t)K, sizeof(double));
    double *vals = cs_calloc((size_t)K, sizeof(double)), *vecs = cs_malloc(sizeof(double) * (size_t)n * (size_t)K);
    cs_status st = res->mode_hz && vals && vecs ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_linkage_modes_def md = cs_linkage_modes_def_default();
    md.metric = CS_MODES_MASS, md.fixed = r->res.fixed;
    cs_eigen_report er;
    if (st == CS_OK) st = cs_linkage_lowest_modes(r->lk, &md, K, vals, vecs, &er, err);
    for (int k = 0; k < K && st == CS_OK; ++k) {
        res->mode_hz[k] = sqrt(fmax(vals[k], 0)) / (2 * CS_PI);
        char title[64], sub[128];
        snprintf(title, sizeof title, "mode %d of the loaded state", k + 1);
        snprintf(sub, sizeof sub, "%.6g Hz%s", res->mode_hz[k], vals[k] < 0 ? " (negative eigenvalue: unstable)" : "");
        fprintf(stderr, "analyze: mode %d: %.6g Hz\n", k + 1, res->mode_hz[k]);
        st = cs_analyze_mode_outputs(r, vecs + (size_t)k * (size_t)n, cs_atomic_dir_file(r->out, r->out_mode0 + 2 * k + 1),
                                     cs_atomic_dir_file(r->out, r->out_mode0 + 2 * k), title, sub, err);
    }
    cs_free(vals), cs_free(vecs);
    return st;
}

static cs_status cs_analyze_ramp(cs_analyze_run *r, cs_error *err)
{
    cs_linkage *lk = r->lk;
    cs_linkage_snapshot_restore(r->res.deployed, lk);
    cs_status st = cs_linkage_set_load_factor(lk, 0.0, err);
    cs_load_ramp_def d = cs_load_ramp_def_default();
    d.fixed = r->res.fixed, d.verbose = true;
    if (r->a->ramp_max > 0) d.lambda_max = r->a->ramp_max;
    d.materials = cs_linkage_file_stress(r->file);
    d.stress_limit = r->res.min_yield > 0 ? r->res.min_yield : 0;
    int64_t n = cs_linkage_nvars(lk);
    double *mode = cs_malloc(sizeof(double) * (size_t)n);
    if (st == CS_OK && !mode) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (st == CS_OK) st = cs_linkage_load_ramp(lk, &d, mode, &r->res.ramp, err);
    if (st == CS_OK) {
        r->res.has_ramp = true;
        static const char *const ends[] = {"critical point (lowest eigenvalue crosses zero)", "stress limit",
                                           "largest load factor reached", "step limit"};
        char sub[200];
        snprintf(sub, sizeof sub, "load factor %.6g: %s", r->res.ramp.lambda_critical, ends[r->res.ramp.end]);
        fprintf(stderr, "analyze: ramp: %s\n", sub);
        st = cs_analyze_mode_outputs(r, mode, cs_atomic_dir_file(r->out, r->out_buckling), NULL,
                                     "lowest mode at the last stable load factor", sub, err);
    }
    cs_free(mode);
    return st;
}

/* Pictures of the loaded state, loaded.json, the reports. */
static cs_status cs_analyze_write(cs_analyze_run *r, cs_error *err)
{
    cs_linkage *lk = r->lk;
    cs_analysis_result *res = &r->res;
    char sub[200];
    cs_linkage_picture_def d = cs_linkage_picture_def_default();
    d.ghost = r->res.ghost, d.title = "displacement under the loads (deployed state in grey)";
    snprintf(sub, sizeof sub, "max displacement %.4g mm", res->max_displacement * 1e3);
    d.subtitle = sub, d.scalar_label = "displacement (mm)", d.scalar_unit = 1e-3, d.scalar_floor = 1e-9;
    cs_status st = cs_linkage_picture_png(cs_atomic_dir_file(r->out, CS_OUT_DISP), lk, res->vertex_displacement, &d, err);
    d = cs_linkage_picture_def_default();
    d.ghost = r->res.ghost;
    if (isfinite(res->max_utilization)) {
        d.title = "utilization: von Mises stress / yield stress";
        snprintf(sub, sizeof sub, "max %.4g (rod %lld)%s", res->max_utilization, (long long)res->max_utilization_rod,
                 res->max_utilization > 1 ? ": ABOVE 1" : "");
        d.scalar_label = "utilization", d.scalar_unit = 1, d.scalar_floor = 1;
        d.subtitle = sub;
        if (st == CS_OK)
            st = cs_linkage_picture_png(cs_atomic_dir_file(r->out, CS_OUT_UTIL), lk, res->vertex_utilization, &d, err);
    } else {
        d.title = "von Mises stress (no yield stress in the materials: no utilization)";
        snprintf(sub, sizeof sub, "max %.4g MPa", res->max_stress * 1e-6);
        d.subtitle = sub;
        if (st == CS_OK) st = cs_linkage_picture_png(cs_atomic_dir_file(r->out, CS_OUT_UTIL), lk, res->vertex_stress, &d, err);
    }
    return st;
}

static int cs_analyze_go(cs_analyze_run *r, cs_error *err)
{
    const cs_analyze_args *a = r->a;
    if (!cs_analyze_names(r)) {
        cs_cli_error("out of memory");
        return CS_EXIT_INTERNAL;
    }
    if (!(r->out = cs_atomic_dir_open(a->outdir, (const char *const *)r->names, err))) {
        cs_cli_error("%s", err->message);
        return cs_cli_exit_code(err->status);
    }
    cs_status st = cs_analyze_solve(r, err);
    if (st < 0) {
        if (r->res.solved) cs_cli_error("%s: equilibrium: %s", a->input, err->message);
        else cs_cli_error("%s", err->message);
        return cs_cli_exit_code(st);
    }
    const cs_newton_report nr = r->res.newton;
    fprintf(stderr, "analyze: equilibrium: %s, %d iterations, max displacement %.6g mm, max von Mises %.6g MPa\n",
            st == CS_OK ? (nr.stable ? "stable" : "not stable") : cs_status_name(st), nr.iterations,
            r->res.max_displacement * 1e3, r->res.max_stress * 1e-6);
    cs_analysis_warnings("analyze", a->input, &r->res);
    if (!(r->loaded = cs_linkage_snapshot_create(r->lk, err))) st = err->status;
    cs_status ws = r->loaded ? cs_analyze_write(r, err) : err->status;
    if (ws == CS_OK && a->modes > 0) ws = cs_analyze_modes(r, err);
    if (ws == CS_OK && a->ramp) ws = cs_analyze_ramp(r, err);
    if (ws == CS_OK) { /* the loaded state as a linkage file: its energy without the loads */
        cs_linkage_snapshot_restore(r->loaded, r->lk);
        ws = cs_linkage_set_loads(r->lk, NULL, err);
        if (ws == CS_OK) ws = cs_linkage_file_write(r->file, r->lk, NULL, cs_atomic_dir_file(r->out, CS_OUT_LOADED), err);
    }
    if (ws == CS_OK)
        ws = cs_analysis_report_write(cs_atomic_dir_file(r->out, CS_OUT_JSON), cs_atomic_dir_file(r->out, CS_OUT_MD),
                                      a->input, a->loads, r->lk, r->res.supports, r->res.nsupports, &r->res, err);
    if (ws == CS_OK) ws = cs_atomic_dir_commit(&r->out, err);
    if (ws != CS_OK) {
        cs_cli_error("%s", err->message);
        return cs_cli_exit_code(ws);
    }
    if (st != CS_OK) {
        cs_cli_error("warning: %s: the loaded equilibrium did not converge (%s); outputs written to %s", a->input,
                     cs_status_name(st), a->outdir);
        return CS_EXIT_NOT_CONVERGED;
    }
    if (!nr.stable) {
        cs_cli_error("warning: %s: the loaded equilibrium is not stable; outputs written to %s", a->input, a->outdir);
        return CS_EXIT_UNSTABLE;
    }
    return CS_EXIT_OK;
}

int cs_cmd_analyze(int argc, char **argv)
{
    cs_analyze_args a;
    memset(&a, 0, sizeof a);
    int code = cs_analyze_parse(argc, argv, &a);
    if (code == -1) return CS_EXIT_OK;
    if (code != CS_EXIT_OK) return code;
    cs_error err;
    cs_error_clear(&err);
    cs_analyze_run r;
    memset(&r, 0, sizeof r);
    r.a = &a;
    if (!(r.file = cs_linkage_file_load(a.input, &err)) || !(r.loads = cs_loads_file_load(a.loads, &err))) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(err.status);
    } else if (!cs_linkage_file_has_state(r.file)) {
        cs_cli_error("%s: no saved state: analyze a deployed linkage (written by 'cshell deploy' or 'cshell optimize')",
                     a.input);
        code = CS_EXIT_INPUT;
    } else if (!(r.lk = cs_linkage_file_create(r.file, &err))) {
        cs_cli_error("%s: %s", a.input, err.message);
        code = cs_cli_exit_code(err.status);
    } else {
        code = cs_analyze_go(&r, &err);
    }
    cs_analyze_free(&r);
    return code;
}
