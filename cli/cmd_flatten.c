/* `cshell flatten`: the planarization of inverse design (thesis §3.6, Appendix A.5) — a flat
 * C-shell layout for a target surface (cshell.surface/1) written as a design (cshell.design/1:
 * splines through the flat joints) that `cshell deploy` and `cshell optimize --target` take
 * (docs/cli.md). The planarization is library code (include/cshell/planarize.h); this file reads
 * the command line, prints the measures before and after, and writes the files. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pipeline.h"

static const char cs_flatten_help[] =
    "usage: cshell flatten SURFACE.json|MESH.obj [--topology a|b] [--rows R] [--cols C] -o DESIGN.json [options]\n\n"
    "Planarization (thesis 3.6): lay a regular grid of joints on the target surface (a B-spline\n"
    "patch, cshell.surface/1), along its uv-isolines (topology a) or along the isolines turned by\n"
    "45 degrees (b: the points of the R x C uv-grid with i + j even), and find the flat joints and\n"
    "their places on the surface that minimize E_len + E_alpha + E_eq + E_bnd (segment lengths kept,\n"
    "a uniform opening, the straight-segment linkage at equilibrium under a uniform torque, the\n"
    "boundary kept) with every flat quadrilateral valid. The flat layout is written as a design:\n"
    "splines through the flat joints, deployment defaults to the mean opening angle on the surface.\n"
    "SURFACE may also be an OBJ triangle mesh with texture coordinates (vt): its uv chart is the\n"
    "parameterization. A layout that does not keep the segment lengths within 5 % or whose flat\n"
    "opening angles leave [10, 170] degrees is not reachable: a warning says which measure failed\n"
    "and the likely cause (docs/inverse.md). Lengths in metres unless marked, angles in degrees.\n\n"
    "grid:\n"
    "      --topology a|b        default a\n"
    "      --rows R, --cols C    uv-grid points along v and u, 2..200 (b: 3..200), default 10 x 10\n"
    "      --shear DEG           angle between the families in the initial flat grid, default 60\n"
    "terms (thesis defaults):\n"
    "      --w-len W             default 5000\n"
    "      --w-alpha W           default 5\n"
    "      --w-eq W              default 0.01\n"
    "      --w-bnd W             default 5\n"
    "      --area-eps E          quadrilateral triangles of signed area >= E times the surface area,\n"
    "                            in [0, 0.01), default 1e-5\n"
    "optimizer:\n"
    "      --method M            newton-cg (default), ipopt or slsqp\n"
    "      --max-iterations N    default 1000\n"
    "      --time-limit S        stop after the iteration that passes S seconds\n"
    "      --ftol X              converged when E changed by at most X relatively over 10 iterations,\n"
    "                            in [0, 1], default 1e-9\n"
    "      --verbose             one line per optimizer iteration\n"
    "beams and design (as cshell generate):\n"
    "      --young GPA, --poisson NU, --density KG_M3   default 26, 0.28, 1900 (GFRP)\n"
    "      --width MM, --thickness MM                   default 10, 1.5\n"
    "      --control-points K    per segment, 0..100, default 1 (zero offsets)\n"
    "      --edges-per-segment N default 10 (5 to 10000)\n"
    "      --deploy-steps K      deployment default of the file, default 20\n"
    "      --name TEXT           default the surface's file name; --description TEXT default the command\n"
    "outputs:\n"
    "  -o, --output FILE         the design (required)\n"
    "      --report FILE         the measures before and after (cshell.flatten-report/1, JSON)\n"
    "  -h, --help                show this help\n\n"
    "stderr: the grid, the measures before and after (segment length deviation %, residual force per\n"
    "joint, flat opening angles), the optimizer's outcome and the design's summary.\n\n"
    "exit codes: 0 design written (converged, or stopped by the iteration or time budget), 2 usage\n"
    "error, 3 invalid surface file (or a surface singular at a grid point), 4 file not readable or\n"
    "writable, 5 the optimizer failed (the best layout is written), 6 internal error.\n";

const cs_cli_option cs_flatten_options[] = {
    [F_OUTPUT] = {"output", 'o', true},         [F_REPORT] = {"report", 0, true},
    [F_TOPOLOGY] = {"topology", 0, true},       [F_ROWS] = {"rows", 0, true},
    [F_COLS] = {"cols", 0, true},               [F_SHEAR] = {"shear", 0, true},
    [F_WLEN] = {"w-len", 0, true},              [F_WALPHA] = {"w-alpha", 0, true},
    [F_WEQ] = {"w-eq", 0, true},                [F_WBND] = {"w-bnd", 0, true},
    [F_EPS] = {"area-eps", 0, true},            [F_METHOD] = {"method", 0, true},
    [F_MAXIT] = {"max-iterations", 0, true},    [F_TIME] = {"time-limit", 0, true},
    [F_FTOL] = {"ftol", 0, true},               [F_VERBOSE] = {"verbose", 0, false},
    [F_YOUNG] = {"young", 0, true},             [F_POISSON] = {"poisson", 0, true},
    [F_DENSITY] = {"density", 0, true},         [F_WIDTH] = {"width", 0, true},
    [F_THICKNESS] = {"thickness", 0, true},     [F_K] = {"control-points", 0, true},
    [F_EDGES] = {"edges-per-segment", 0, true}, [F_DSTEPS] = {"deploy-steps", 0, true},
    [F_NAME] = {"name", 0, true},               [F_DESC] = {"description", 0, true},
    [F_HELP] = {"help", 'h', false},            {NULL, 0, false},
};

bool cs_flatten_option(const char *c, const char *name, cs_flatten_args *a, int k, const char *v)
{
    const char *nm = name ? name : cs_flatten_options[k].name;
    int n = 0;
    bool ok = true;
    switch (k) {
    case F_OUTPUT: a->output = v; break;
    case F_REPORT: a->report = v; break;
    case F_NAME: a->name = v; break;
    case F_DESC: a->description = v; break;
    case F_VERBOSE: a->opt.verbosity = 1; break;
    case F_TOPOLOGY:
        if (!(ok = cs_plan_topology_from_name(v, &a->plan.topology)))
            cs_cli_usage_error(c, "option '--topology': '%s' is not a or b", v);
        break;
    case F_METHOD:
        if (!(ok = cs_opt_method_from_name(v, &a->opt.method)))
            cs_cli_usage_error(c, "option '--%s': '%s' is not newton-cg, ipopt or slsqp", nm, v);
        break;
    case F_ROWS: ok = cs_cli_int(c, "rows", v, 2, 200, &n), a->plan.rows = n; break;
    case F_COLS: ok = cs_cli_int(c, "cols", v, 2, 200, &n), a->plan.cols = n; break;
    case F_SHEAR: ok = cs_cli_number(c, "shear", v, 0, 180, true, &a->plan.shear_deg); break;
    case F_WLEN: ok = cs_cli_number(c, "w-len", v, 0, 1e12, false, &a->plan.w_len); break;
    case F_WALPHA: ok = cs_cli_number(c, "w-alpha", v, 0, 1e12, false, &a->plan.w_alpha); break;
    case F_WEQ: ok = cs_cli_number(c, "w-eq", v, 0, 1e12, false, &a->plan.w_eq); break;
    case F_WBND: ok = cs_cli_number(c, "w-bnd", v, 0, 1e12, false, &a->plan.w_bnd); break;
    case F_EPS:
        ok = cs_cli_number(c, "area-eps", v, 0, 0.01, false, &a->plan.area_eps);
        if (ok && !(a->plan.area_eps < 0.01)) ok = false, cs_cli_usage_error(c, "option '--area-eps': must be below 0.01");
        break;
    case F_MAXIT: ok = cs_cli_int(c, nm, v, 0, 100000000, &n), a->opt.max_iterations = n; break;
    case F_TIME: ok = cs_cli_positive(c, nm, v, &a->opt.time_limit); break;
    case F_FTOL: ok = cs_cli_number(c, nm, v, 0, 1, false, &a->opt.ftol_rel); break;
    case F_YOUNG: ok = cs_cli_positive(c, "young", v, &a->young_gpa); break;
    case F_POISSON: ok = cs_cli_number(c, "poisson", v, -1, 0.5, true, &a->poisson); break;
    case F_DENSITY: ok = cs_cli_positive(c, "density", v, &a->density); break;
    case F_WIDTH: ok = cs_cli_positive(c, "width", v, &a->width_mm); break;
    case F_THICKNESS: ok = cs_cli_positive(c, "thickness", v, &a->thickness_mm); break;
    case F_K: ok = cs_cli_int(c, "control-points", v, 0, 100, &a->k); break;
    case F_EDGES: ok = cs_cli_int(c, "edges-per-segment", v, 5, 10000, &a->edges); break;
    case F_DSTEPS: ok = cs_cli_int(c, "deploy-steps", v, 1, 100000, &a->dsteps); break;
    }
    return ok;
}

/* Parse the command line: CS_EXIT_OK to go on, -1 after --help, else a usage exit code. */
static int parse(int argc, char **argv, cs_flatten_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "flatten", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, cs_flatten_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == F_HELP) {
            fputs(cs_flatten_help, stdout);
            return -1;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a->input) return cs_cli_usage_error("flatten", "unexpected argument '%s'", value);
            a->input = value;
        } else if (!cs_flatten_option("flatten", NULL, a, k, value)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a->input) return cs_cli_usage_error("flatten", "missing the surface file (SURFACE.json)");
    if (!a->output) return cs_cli_usage_error("flatten", "missing the design file (-o DESIGN.json)");
    if (a->plan.topology == CS_PLAN_DIAGONAL && (a->plan.rows < 3 || a->plan.cols < 3))
        return cs_cli_usage_error("flatten", "topology b needs --rows and --cols of at least 3");
    const cs_cli_file files[] = {{a->input, "surface", false}, {a->output, "-o", true}, {a->report, "--report", true}};
    if (!cs_cli_distinct("flatten", 3, files)) return CS_EXIT_USAGE;
    cs_error err; /* the outputs can be written: checked before the work */
    cs_error_clear(&err);
    if (cs_atomic_check(a->output, &err) != CS_OK || (a->report && cs_atomic_check(a->report, &err) != CS_OK)) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    return CS_EXIT_OK;
}

static void report_state(cs_atomic_file *f, cs_error *err, const char *key, const cs_planarize_terms *t,
                         const cs_planarize_metrics *m, bool comma)
{
    cs_atomic_printf(f, err, "  \"%s\": {\n", key);
    cs_cli_json_number(f, err, "objective", t->total, true);
    cs_cli_json_number(f, err, "e_len", t->len, true);
    cs_cli_json_number(f, err, "e_alpha", t->alpha, true);
    cs_cli_json_number(f, err, "e_eq", t->eq, true);
    cs_cli_json_number(f, err, "e_bnd", t->bnd, true);
    cs_cli_json_number(f, err, "length_deviation_max", m->length_dev_max, true);
    cs_cli_json_number(f, err, "length_deviation_mean", m->length_dev_mean, true);
    cs_cli_json_number(f, err, "force_max", m->force_max, true);
    cs_cli_json_number(f, err, "force_mean", m->force_mean, true);
    cs_cli_json_number(f, err, "torque", m->torque, true);
    cs_cli_json_number(f, err, "flat_angle_min_deg", m->flat_angle_min / CS_DEG, true);
    cs_cli_json_number(f, err, "flat_angle_max_deg", m->flat_angle_max / CS_DEG, true);
    cs_cli_json_number(f, err, "deployed_angle_mean_deg", m->deployed_angle_mean / CS_DEG, true);
    cs_cli_json_number(f, err, "min_constraint", m->min_constraint, false);
    cs_atomic_printf(f, err, "  }%s\n", comma ? "," : "");
}

cs_status cs_flatten_write_report(const cs_flatten_run *r, const char *path, const char *design, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    const cs_flatten_args *a = r->a;
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.flatten-report/1\",\n");
    cs_cli_json_string(f, err, "surface", a->input);
    cs_cli_json_string(f, err, "design", design);
    cs_cli_json_string(f, err, "topology", cs_plan_topology_name(a->plan.topology));
    cs_cli_json_string(f, err, "method", cs_opt_method_name(a->opt.method));
    cs_cli_json_string(f, err, "status", cs_opt_status_name(r->res.rep.status));
    cs_cli_json_string(f, err, "message", r->res.rep.message);
    cs_atomic_printf(f, err, "  \"rows\": %lld,\n  \"cols\": %lld,\n  \"joints\": %lld,\n  \"curves\": %lld,\n"
                     "  \"segments\": %lld,\n  \"quadrilaterals\": %lld,\n  \"iterations\": %lld,\n  \"evaluations\": %lld,\n"
                     "  \"seconds\": %.6g,\n  \"length_scale\": %.17g,\n", (long long)a->plan.rows, (long long)a->plan.cols,
                     (long long)cs_planarize_njoints(r->res.p), (long long)cs_planarize_ncurves(r->res.p),
                     (long long)cs_planarize_nedges(r->res.p), (long long)cs_planarize_nquads(r->res.p),
                     (long long)r->res.rep.iterations, (long long)r->res.rep.evaluations, r->res.rep.seconds,
                     cs_planarize_length_scale(r->res.p));
    cs_atomic_printf(f, err, "  \"weights\": {\n");
    cs_cli_json_number(f, err, "len", a->plan.w_len, true);
    cs_cli_json_number(f, err, "alpha", a->plan.w_alpha, true);
    cs_cli_json_number(f, err, "eq", a->plan.w_eq, true);
    cs_cli_json_number(f, err, "bnd", a->plan.w_bnd, true);
    cs_cli_json_number(f, err, "area_eps", a->plan.area_eps, false);
    cs_atomic_printf(f, err, "  },\n");
    report_state(f, err, "initial", &r->res.t0, &r->res.m0, true);
    report_state(f, err, "final", &r->res.t1, &r->res.m1, true);
    /* the design's opening angles (Fig. 3.14 bottom): their range and histogram over [0, 180) */
    const cs_angle_stats *s = &r->res.angles;
    cs_atomic_printf(f, err, "  \"flat_angles\": {\n");
    cs_cli_json_number(f, err, "min_deg", s->min / CS_DEG, true);
    cs_cli_json_number(f, err, "max_deg", s->max / CS_DEG, true);
    cs_cli_json_number(f, err, "mean_deg", s->mean / CS_DEG, true);
    cs_cli_json_number(f, err, "bin_width_deg", 180.0 / (double)s->nbins, true);
    cs_atomic_printf(f, err, "    \"histogram\": [");
    for (int64_t b = 0; b < s->nbins; ++b) cs_atomic_printf(f, err, "%s%lld", b ? ", " : "", (long long)s->hist[b]);
    cs_atomic_printf(f, err, "]\n  },\n");
    cs_atomic_printf(f, err, "  \"admissible\": {\n");
    cs_cli_json_number(f, err, "max_length_deviation", CS_FLATTEN_MAX_LENGTH_DEV, true);
    cs_cli_json_number(f, err, "min_angle_deg", CS_FLATTEN_MIN_ANGLE_DEG, true);
    cs_atomic_printf(f, err, "    \"lengths_kept\": %s,\n    \"angles_inside\": %s,\n    \"reachable\": %s\n  },\n",
                     r->res.lengths_kept ? "true" : "false", r->res.angles_inside ? "true" : "false",
                     r->res.lengths_kept && r->res.angles_inside ? "true" : "false");
    cs_cli_json_string(f, err, "verdict", r->res.verdict);
    cs_atomic_printf(f, err, "  \"reachable\": %s\n}\n", r->res.lengths_kept && r->res.angles_inside ? "true" : "false");
    return cs_atomic_commit(&f, err);
}

int cs_flatten_write_design(const cs_flatten_run *r, const char *path, const char *shown, const char *cmd, int argc,
                            char **argv)
{
    const cs_flatten_args *a = r->a;
    cs_error err;
    cs_error_clear(&err);
    static const char *const outputs[] = {"-o", "--output", "--report", NULL};
    char *desc = cs_cli_command_line(cmd, argc, argv, outputs), name[256], fallback[64];
    const char *base = strrchr(a->input, '/');
    snprintf(name, sizeof name, "%s", base ? base + 1 : a->input);
    char *dot = strrchr(name, '.');
    if (dot && dot != name) *dot = '\0';
    snprintf(fallback, sizeof fallback, "cshell %s", cmd);
    const cs_layout *L = &r->res.layout;
    cs_design_write_def w = cs_design_write_def_default();
    w.name = a->name ? a->name : name;
    w.description = a->description ? a->description : (desc ? desc : fallback);
    w.E = a->young_gpa * 1e9, w.nu = a->poisson, w.density = a->density;
    w.width = a->width_mm * 1e-3, w.height = a->thickness_mm * 1e-3;
    w.control_points = a->k, w.edges_per_segment = a->edges;
    w.nnodes = L->nnodes, w.xy = L->xy, w.ncurves = L->ncurves, w.curves = L->curves;
    w.deploy_angle_deg = r->res.m1.deployed_angle_mean / CS_DEG, w.deploy_steps = a->dsteps;
    cs_status st = cs_design_file_write(&w, path, &err);
    cs_free(desc);
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(st);
    }
    const cs_angle_stats *s = &r->res.angles;
    fprintf(stderr, "flatten: design: %lld nodes, %lld curves, %lld segments, k = %d; opening angles of its splines "
            "%.2f .. %.2f deg (range %.2f); deploys to %.2f deg -> %s\n", (long long)L->nnodes, (long long)L->ncurves,
            (long long)cs_layout_nsegments(L), a->k, s->min / CS_DEG, s->max / CS_DEG, s->range / CS_DEG,
            w.deploy_angle_deg, shown ? shown : path);
    return CS_EXIT_OK;
}

/* The library's progress lines on stderr. */
static void flatten_log(void *ctx, const char *line)
{
    (void)ctx;
    fprintf(stderr, "flatten: %s\n", line);
}

int cs_flatten_solve(cs_flatten_run *r, const cs_flatten_args *a, const cs_surface *s)
{
    cs_error err;
    cs_error_clear(&err);
    memset(r, 0, sizeof *r);
    r->a = a;
    cs_flatten_def d = cs_flatten_def_default();
    d.plan = a->plan, d.opt = a->opt;
    d.young = a->young_gpa * 1e9, d.poisson = a->poisson, d.density = a->density;
    d.width = a->width_mm * 1e-3, d.thickness = a->thickness_mm * 1e-3;
    d.control_points = a->k, d.edges_per_segment = a->edges;
    d.name = a->input, d.log = flatten_log;
    cs_status st = cs_flatten(s, &d, &r->res, &err);
    if (st == CS_OK) return CS_EXIT_OK;
    switch (r->res.stage) {
    case CS_FLATTEN_SETUP: cs_cli_error("%s", err.message); return cs_cli_exit_code(st);
    case CS_FLATTEN_INITIAL:
        cs_cli_error("%s", err.message);
        return st == CS_NOT_CONVERGED ? CS_EXIT_INPUT : cs_cli_exit_code(st);
    case CS_FLATTEN_FINAL: cs_cli_error("flatten: %s", err.message); return CS_EXIT_INTERNAL;
    default: cs_cli_error("flatten: %s", err.message); return cs_cli_exit_code(st);
    }
}

int cs_flatten_outcome(const cs_flatten_run *r)
{
    if (r->res.rep.status == CS_OPT_ERROR) return CS_EXIT_INTERNAL;
    if (r->res.rep.status == CS_OPT_FAILED_EVALUATIONS || r->res.rep.status == CS_OPT_STALLED) {
        cs_cli_error("warning: %s: the optimizer did not converge (%s); the best layout was written", r->a->input,
                     r->res.rep.message);
        return CS_EXIT_NOT_CONVERGED;
    }
    return CS_EXIT_OK;
}

void cs_flatten_run_free(cs_flatten_run *r)
{
    cs_flatten_result_free(&r->res);
    memset(r, 0, sizeof *r);
}

cs_surface *cs_flatten_load_surface(const char *path, int *code)
{
    cs_error err;
    cs_error_clear(&err);
    cs_surface *s = NULL;
    if (!cs_cli_ends_with(path, ".obj")) {
        s = cs_surface_load(path, &err);
    } else {
        cs_trimesh *m = cs_trimesh_load(path, NULL, &err);
        s = m ? cs_planarize_mesh_surface(m, path, &err) : NULL;
        if (s && !cs_trimesh_uvs(m))
            fprintf(stderr, "flatten: %s: no texture coordinates (vt): its harmonic chart onto the unit square is the "
                    "surface's uv\n", path);
        cs_trimesh_destroy(&m);
    }
    if (!s) cs_cli_error("%s", err.message);
    *code = s ? CS_EXIT_OK : cs_cli_exit_code(err.status);
    return s;
}

static int run(const cs_flatten_args *a, int argc, char **argv)
{
    cs_error err;
    cs_error_clear(&err);
    int code;
    cs_surface *s = cs_flatten_load_surface(a->input, &code);
    if (!s) return code;
    cs_flatten_run r;
    code = cs_flatten_solve(&r, a, s);
    if (code == CS_EXIT_OK && r.res.verdict[0])
        cs_cli_error("warning: %s: the surface is not reachable with this grid: %s", a->input, r.res.verdict);
    if (code == CS_EXIT_OK) code = cs_flatten_write_design(&r, a->output, NULL, "flatten", argc, argv);
    cs_status st;
    if (code == CS_EXIT_OK && a->report && (st = cs_flatten_write_report(&r, a->report, a->output, &err)) != CS_OK) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(st);
    }
    if (code == CS_EXIT_OK) code = cs_flatten_outcome(&r);
    cs_flatten_run_free(&r);
    cs_surface_destroy(&s);
    return code;
}

cs_flatten_args cs_flatten_args_default(void)
{
    cs_flatten_args a;
    memset(&a, 0, sizeof a);
    a.plan = cs_planarize_def_default();
    a.opt = cs_planarize_opt_def_default();
    a.young_gpa = 26, a.poisson = 0.28, a.density = 1900, a.width_mm = 10, a.thickness_mm = 1.5;
    a.k = 1, a.edges = 10, a.dsteps = 20;
    return a;
}

int cs_cmd_flatten(int argc, char **argv)
{
    cs_flatten_args a = cs_flatten_args_default();
    int code = parse(argc, argv, &a);
    if (code == CS_EXIT_OK) code = run(&a, argc, argv);
    return code < 0 ? CS_EXIT_OK : code;
}
