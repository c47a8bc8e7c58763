/* `cshell inverse`: the inverse-design pipeline (thesis §3.6–3.7, docs/inverse.md): planarization
 * of a target surface (the stage of `cshell flatten`), its flat layout as a spline design, and the
 * design optimization of that design with the surface itself as target (the stage of `cshell
 * optimize`), all into one output directory replaced as a whole. The stages are the functions of
 * cli/pipeline.h; this file joins their options, writes the planarization report and stops at an
 * unreachable surface (thesis Fig. 3.19). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pipeline.h"

static const char cs_inverse_help[] =
    "usage: cshell inverse SURFACE.json|MESH.obj [--topology a|b] [--rows R] [--cols C] -o OUTDIR [options]\n\n"
    "Inverse design (thesis 3.6-3.7): planarize the target surface (as `cshell flatten`: a grid of\n"
    "joints on it, flattened so that its segment lengths are kept), write the flat layout as a spline\n"
    "design, and optimize that design so that its deployed state fits the surface (as `cshell\n"
    "optimize`, the target the surface tessellated on a uv grid). SURFACE is a cshell.surface/1\n"
    "file or an OBJ triangle mesh with texture coordinates (vt) as its uv chart.\n\n"
    "Every option of `cshell flatten` except -o and --report, with its optimizer's options renamed\n"
    "--flatten-method, --flatten-max-iterations, --flatten-time-limit, --flatten-ftol and\n"
    "--flatten-verbose; every option of `cshell optimize` except -o, --target and --resume (see\n"
    "their --help), and:\n"
    "  -o, --output DIR          output directory (created, replaced as a whole at the end):\n"
    "                            design.json (the flat design), planarization.json, planarization.md,\n"
    "                            flat_angles.png, and the outputs of `cshell optimize` (optimized.json,\n"
    "                            deployed.json, report.json, report.md, pictures, cut files, ...)\n"
    "      --target-cells N      cells per direction of the surface's target mesh, 2..1024, default 64\n"
    "  -h, --help                show this help\n\n"
    "An unreachable surface (the planarization did not keep the segment lengths within 5 %, or a flat\n"
    "opening angle left [10, 170] degrees) is reported in planarization.json/.md and on stderr with\n"
    "the likely cause; the optimization is not run and the exit code is 7.\n\n"
    "exit codes: 0 outputs written, 2 usage error, 3 invalid surface file, 4 file not readable or\n"
    "writable, 5 the start could not be deployed or the optimizer failed, 6 internal error,\n"
    "7 the surface is not reachable with this grid (the planarization outputs written).\n";

enum { I_OUTPUT, I_CELLS, I_HELP, I_OWN };
/* The combined table: the command's own options, then flatten's, then optimize's. */
enum { STAGE_OWN, STAGE_FLATTEN, STAGE_OPTIMIZE };

typedef struct inverse_args {
    const char *input, *outdir;
    int cells;
    cs_flatten_args flat;
    cs_optimize_args opt;
    cs_cli_option table[CS_CLI_MAX_OPTIONS + 1];
    int stage[CS_CLI_MAX_OPTIONS], index[CS_CLI_MAX_OPTIONS];
    char renamed[5][32];
} inverse_args;

static void add_option(inverse_args *a, int *n, cs_cli_option o, int stage, int index)
{
    CS_ASSERT(*n < CS_CLI_MAX_OPTIONS);
    a->table[*n] = o, a->stage[*n] = stage, a->index[*n] = index;
    ++*n;
}

/* Flatten's optimizer options share their names with optimize's: here they get a prefix. */
static void build_table(inverse_args *a)
{
    int n = 0, nr = 0;
    add_option(a, &n, (cs_cli_option){"output", 'o', true, false}, STAGE_OWN, I_OUTPUT);
    add_option(a, &n, (cs_cli_option){"target-cells", 0, true, false}, STAGE_OWN, I_CELLS);
    add_option(a, &n, (cs_cli_option){"help", 'h', false, false}, STAGE_OWN, I_HELP);
    for (int k = 0; k < F_COUNT; ++k) {
        if (k == F_OUTPUT || k == F_REPORT || k == F_HELP) continue;
        cs_cli_option o = cs_flatten_options[k];
        if (k == F_METHOD || k == F_MAXIT || k == F_TIME || k == F_FTOL || k == F_VERBOSE) {
            snprintf(a->renamed[nr], sizeof a->renamed[nr], "flatten-%s", o.name);
            o.name = a->renamed[nr++];
        }
        add_option(a, &n, o, STAGE_FLATTEN, k);
    }
    for (int k = 0; k < O_COUNT; ++k)
        if (k != O_OUTPUT && k != O_TARGET && k != O_RESUME && k != O_HELP)
            add_option(a, &n, cs_optimize_options[k], STAGE_OPTIMIZE, k);
    a->table[n] = (cs_cli_option){NULL, 0, false, false};
}

/* Parse the command line: CS_EXIT_OK to go on, -1 after --help, else a usage exit code. */
static int parse(int argc, char **argv, inverse_args *a)
{
    const char *c = "inverse";
    cs_cli_args it;
    cs_cli_args_init(&it, c, argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, a->table, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == CS_CLI_POSITIONAL) {
            if (a->input) return cs_cli_usage_error(c, "unexpected argument '%s'", value);
            a->input = value;
            continue;
        }
        bool ok = true;
        if (a->stage[k] == STAGE_FLATTEN) ok = cs_flatten_option(c, a->table[k].name, &a->flat, a->index[k], value);
        else if (a->stage[k] == STAGE_OPTIMIZE) ok = cs_optimize_option(c, a->index[k], value, &a->opt);
        else if (a->index[k] == I_OUTPUT) a->outdir = value;
        else if (a->index[k] == I_CELLS) ok = cs_cli_int(c, "target-cells", value, 2, 1024, &a->cells);
        else {
            fputs(cs_inverse_help, stdout);
            return -1;
        }
        if (!ok) return CS_EXIT_USAGE;
    }
    if (!a->input) return cs_cli_usage_error(c, "missing the surface file (SURFACE.json or MESH.obj)");
    if (!a->outdir) return cs_cli_usage_error(c, "missing the output directory (-o DIR)");
    if (a->flat.plan.topology == CS_PLAN_DIAGONAL && (a->flat.plan.rows < 3 || a->flat.plan.cols < 3))
        return cs_cli_usage_error(c, "topology b needs --rows and --cols of at least 3");
    if (a->opt.no_min_angle && !isnan(a->opt.min_angle))
        return cs_cli_usage_error(c, "give at most one of '--min-angle' and '--no-min-angle'");
    const cs_cli_file files[] = {{a->input, "surface", false}, {a->outdir, "-o", true}};
    if (!cs_cli_distinct(c, 2, files)) return CS_EXIT_USAGE;
    return CS_EXIT_OK;
}

/* The files of OUTDIR: optimize's, then the planarization's. */
enum { OUT_FLAT = CS_OPTIMIZE_NOUTPUTS, OUT_PLAN, OUT_PLAN_MD, OUT_ANGLES, OUT_ALL };

static void measures_md(cs_atomic_file *f, cs_error *err, const char *when, const cs_planarize_metrics *m)
{
    cs_atomic_printf(f, err, "| %s | %.3f | %.3f | %.4g | %.4g | %.2f | %.2f |\n", when, 100 * m->length_dev_max,
                     100 * m->length_dev_mean, m->force_max, m->force_mean, m->flat_angle_min / CS_DEG,
                     m->flat_angle_max / CS_DEG);
}

/* planarization.md: the measures before and after (thesis Fig. 3.14), the opening-angle histogram
 * of the flat design and the admissibility verdict. */
static cs_status write_plan_md(const cs_flatten_run *r, const char *path, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    const cs_flatten_args *a = r->a;
    cs_atomic_printf(f, err, "# Planarization of %s\n\nTopology %s, %lld x %lld grid: %lld joints, %lld curves; %s after "
                     "%lld iterations (%.2f s).\n\n| | length deviation max (%%) | mean (%%) | residual force per "
                     "joint max (N) | mean (N) | flat angle min (deg) | max (deg) |\n|---|---|---|---|---|---|---|\n",
                     a->input, cs_plan_topology_name(a->plan.topology), (long long)a->plan.rows, (long long)a->plan.cols,
                     (long long)cs_planarize_njoints(r->res.p), (long long)cs_planarize_ncurves(r->res.p),
                     cs_opt_status_name(r->res.rep.status), (long long)r->res.rep.iterations, r->res.rep.seconds);
    measures_md(f, err, "before", &r->res.m0);
    measures_md(f, err, "after", &r->res.m1);
    const cs_angle_stats *s = &r->res.angles;
    double w = 180.0 / (double)s->nbins;
    cs_atomic_printf(f, err, "\nOpening angles of the flat design: %.2f .. %.2f deg, mean %.2f deg "
                     "(flat_angles.png).\n\n| angle (deg) | joints |\n|---|---|\n", s->min / CS_DEG, s->max / CS_DEG,
                     s->mean / CS_DEG);
    for (int64_t b = 0; b < s->nbins; ++b)
        if (s->hist[b]) cs_atomic_printf(f, err, "| %g .. %g | %lld |\n", w * (double)b, w * (double)(b + 1),
                                         (long long)s->hist[b]);
    if (r->res.verdict[0]) cs_atomic_printf(f, err, "\n**Not reachable**: %s.\n", r->res.verdict);
    else cs_atomic_printf(f, err, "\nReachable: segment lengths within %g %%, flat opening angles within [%g, %g] deg.\n",
                          100 * CS_FLATTEN_MAX_LENGTH_DEV, CS_FLATTEN_MIN_ANGLE_DEG, 180 - CS_FLATTEN_MIN_ANGLE_DEG);
    return cs_atomic_commit(&f, err);
}

/* flat_angles.png: the histogram of the flat design's opening angles as a step line. */
static cs_status write_angle_plot(const cs_flatten_run *r, const char *path, cs_error *err)
{
    const cs_angle_stats *s = &r->res.angles;
    int64_t n = 2 * s->nbins + 2;
    double *xy = cs_malloc(sizeof(double) * (size_t)(2 * n));
    if (!xy) return cs_error_set(err, CS_ERR_NOMEM, "inverse: out of memory");
    double w = 180.0 / (double)s->nbins, *x = xy, *y = xy + n;
    x[0] = 0, y[0] = 0;
    for (int64_t b = 0; b < s->nbins; ++b) {
        x[2 * b + 1] = w * (double)b, x[2 * b + 2] = w * (double)(b + 1);
        y[2 * b + 1] = y[2 * b + 2] = (double)s->hist[b];
    }
    x[n - 1] = 180, y[n - 1] = 0;
    cs_plot_series ser = {"joints per bin", n, x, y, {0.2, 0.35, 0.7}, false};
    cs_plot_def d = cs_plot_def_default();
    d.width = 800, d.height = 480;
    d.title = r->res.verdict[0] ? "flat opening angles (not reachable)" : "flat opening angles";
    d.xlabel = "opening angle (deg)", d.ylabel = "joints";
    cs_status st = cs_plot_png(path, &ser, 1, &d, err);
    cs_free(xy);
    return st;
}

/* The planarization's outputs in the staging directory. Returns an exit code (error printed). */
static int write_planarization(const inverse_args *a, const cs_flatten_run *r, cs_atomic_dir *out, int argc,
                               char **argv)
{
    char design[4096];
    snprintf(design, sizeof design, "%s/%s", a->outdir, "design.json");
    int code = cs_flatten_write_design(r, cs_atomic_dir_file(out, OUT_FLAT), design, "inverse", argc, argv);
    if (code != CS_EXIT_OK) return code;
    cs_error err;
    cs_error_clear(&err);
    cs_status st = cs_flatten_write_report(r, cs_atomic_dir_file(out, OUT_PLAN), design, &err);
    if (st == CS_OK) st = write_plan_md(r, cs_atomic_dir_file(out, OUT_PLAN_MD), &err);
    if (st == CS_OK) st = write_angle_plot(r, cs_atomic_dir_file(out, OUT_ANGLES), &err);
    if (st != CS_OK) cs_cli_error("%s", err.message);
    return st == CS_OK ? CS_EXIT_OK : cs_cli_exit_code(st);
}

/* The target of the design optimization: the surface's own mesh when it is a mesh chart, else the
 * patch sampled on a cells × cells uv grid (docs/inverse.md "The target"). */
static cs_trimesh *target_mesh(const cs_surface *s, const char *path, int cells, cs_error *err)
{
    if (cs_surface_is_chart(s)) return cs_trimesh_load(path, NULL, err);
    return cs_surface_mesh(s, cells, cells, err);
}

static int run(inverse_args *a, int argc, char **argv)
{
    int code;
    cs_surface *s = cs_flatten_load_surface(a->input, &code);
    if (!s) return code;
    cs_error err;
    cs_error_clear(&err);
    const char *names[OUT_ALL + 1];
    for (int k = 0; k < CS_OPTIMIZE_NOUTPUTS; ++k) names[k] = cs_optimize_outputs[k];
    names[OUT_FLAT] = "design.json", names[OUT_PLAN] = "planarization.json", names[OUT_PLAN_MD] = "planarization.md";
    names[OUT_ANGLES] = "flat_angles.png", names[OUT_ALL] = NULL;
    cs_atomic_dir *out = cs_atomic_dir_open(a->outdir, names, &err);
    if (!out) {
        cs_cli_error("%s", err.message);
        cs_surface_destroy(&s);
        return cs_cli_exit_code(err.status);
    }
    double t0 = cs_clock_seconds();
    cs_flatten_run fr;
    a->flat.input = a->input;
    code = cs_flatten_solve(&fr, &a->flat, s);
    if (code == CS_EXIT_OK) code = write_planarization(a, &fr, out, argc, argv);
    if (code == CS_EXIT_OK && fr.res.rep.status == CS_OPT_ERROR) code = CS_EXIT_INTERNAL;
    if (code == CS_EXIT_OK && (fr.res.rep.status == CS_OPT_FAILED_EVALUATIONS || fr.res.rep.status == CS_OPT_STALLED))
        fprintf(stderr, "inverse: the planarization stopped early (%s: %s); going on with its best layout\n",
                cs_opt_status_name(fr.res.rep.status), fr.res.rep.message);
    if (code == CS_EXIT_OK && fr.res.verdict[0]) {
        if (cs_atomic_dir_commit(&out, &err) != CS_OK) {
            cs_cli_error("%s", err.message);
            code = cs_cli_exit_code(err.status);
        } else {
            cs_cli_error("%s: not reachable with the %lld x %lld grid of topology %s: %s; design optimization not run "
                         "(planarization outputs in %s)", a->input, (long long)a->flat.plan.rows,
                         (long long)a->flat.plan.cols, cs_plan_topology_name(a->flat.plan.topology), fr.res.verdict,
                         a->outdir);
            code = CS_EXIT_UNREACHABLE;
        }
    }
    if (code == CS_EXIT_OK) {
        cs_trimesh *mesh = target_mesh(s, a->input, a->cells, &err);
        char label[4096];
        snprintf(label, sizeof label, "%s/%s", a->outdir, "design.json");
        a->opt.input = cs_atomic_dir_file(out, OUT_FLAT), a->opt.label = label;
        a->opt.target = a->input, a->opt.outdir = a->outdir;
        if (!mesh) {
            cs_cli_error("%s: the target mesh: %s", a->input, err.message);
            code = cs_cli_exit_code(err.status);
        } else {
            fprintf(stderr, "inverse: design optimization towards %s (%lld triangles)\n", a->input,
                    (long long)cs_trimesh_ntriangles(mesh));
            code = cs_optimize_execute(&a->opt, mesh, &out);
        }
        if (out == NULL) fprintf(stderr, "inverse: %s -> %s in %.1f s\n", a->input, a->outdir, cs_clock_seconds() - t0);
    }
    cs_atomic_dir_abort(&out);
    cs_flatten_run_free(&fr);
    cs_surface_destroy(&s);
    return code;
}

int cs_cmd_inverse(int argc, char **argv)
{
    inverse_args a; /* holds the option table (with the renamed options) for the whole command */
    memset(&a, 0, sizeof a);
    a.flat = cs_flatten_args_default();
    a.opt = cs_optimize_args_default();
    a.cells = 64;
    build_table(&a);
    int code = parse(argc, argv, &a);
    if (code == CS_EXIT_OK) code = run(&a, argc, argv);
    return code < 0 ? CS_EXIT_OK : code;
}
