/* `cshell optimize`: design optimization of a C-shell towards a target surface or target joints
 * (thesis §3.5): the run, its progress lines, checkpoints, and the outputs (docs/cli.md). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <errno.h>
#include <sys/stat.h>

#include "optimize_report.h"
#include "pipeline.h"

static const char cs_optimize_help[] =
    "usage: cshell optimize DESIGN.json --target SURFACE.obj|SURFACE.ply|OTHER.json -o OUTDIR [options]\n\n"
    "Optimize a design (cshell.design/1) so that its deployed state fits a target with low elastic\n"
    "energy (thesis 3.5): J = E/E0 + T + R over the node positions, control-point offsets and the\n"
    "deployed angle, with the smallest flat opening angle kept above a bound. The target is a\n"
    "triangle mesh (OBJ or PLY, in the design's coordinates) or the deployed joints of another\n"
    "design or linkage file with the same joints (deployed with its own settings, or its saved\n"
    "state). One progress line per iteration goes to stderr; Ctrl-C or --time-limit stops after\n"
    "the iteration in progress and writes the best design so far.\n\n"
    "options:\n"
    "  -o, --output DIR        output directory (created): optimized.json, report.json, report.md,\n"
    "                          history.csv, objective.png, initial_deviation.png,\n"
    "                          initial_stress.png, optimized_deviation.png, optimized_stress.png,\n"
    "                          cut.svg, cut.dxf, beams.csv, deployed.obj, deployed.dxf,\n"
    "                          deployed.glb, joints.csv, checkpoint.bin, deployed.json (the\n"
    "                          optimized design deployed)\n"
    "      --target FILE       the target (required)\n"
    "      --angle DEG         deployed average opening angle to start from (default: the design's\n"
    "                          deployment settings, else the target file's)\n"
    "      --fix-angle         keep the deployed angle fixed (default: it is a variable)\n"
    "      --max-iterations N  optimizer iterations in all (default 100; a resumed run counts its\n"
    "                          earlier ones)\n"
    "      --time-limit S      stop after S seconds of this run (default: none)\n"
    "      --ftol X            converged when J changed by at most X relatively over 5 iterations\n"
    "                          (default 1e-5)\n"
    "      --gtol X            converged at a KKT residual of X in the scaled variables (default 1e-6)\n"
    "      --xtol X            converged when rejected steps shrink the trust radius below X in the\n"
    "                          scaled variables (default 1e-6: a micrometre on a metre; 0 = off)\n"
    "      --equilibrium-iterations N\n"
    "                          Newton iterations a trial design's equilibrium may take before the\n"
    "                          trial counts as failed and its step is shortened (default 200)\n"
    "      --resume            continue the run saved in OUTDIR/checkpoint.bin (Newton-CG)\n"
    "      --method M          newton-cg (default), ipopt or slsqp\n"
    "      --hvp               Newton-CG on the exact Hessian-vector products of J (Gauss-Newton in\n"
    "                          the target term) instead of its default L-BFGS model\n"
    "      --w-target W        weight w_T of the target term (default 1000)\n"
    "      --w-fairness W      weight w_ip of the fairness regularizer (default 1)\n"
    "      --w-curvature W     weight w_k of the rest-curvature regularizer (default 0)\n"
    "      --boundary-weight W target weight of the boundary joints relative to the others, on top of\n"
    "                          the design's target_weights (default 1)\n"
    "      --min-angle DEG     smallest flat opening angle epsilon (default 180/128 = 1.40625)\n"
    "      --no-min-angle      no minimum-angle constraint\n"
    "      --max-stress F      keep the deployed von Mises stress (its p-norm, p = 8) below F times the\n"
    "                          material's yield_stress (default: no stress limit)\n"
    "      --no-symmetry       vary every node and offset of a design with a \"symmetry\" (default:\n"
    "                          one copy, the others follow)\n"
    "      --up, --down        buckle the start deployment up or down (default: the design's\n"
    "                          perturbation, else towards the target)\n"
    "  -h, --help              show this help\n\n"
    "OUTDIR is replaced as a whole at the end (the checkpoint is updated in it after every\n"
    "iteration); a run that is killed leaves the previous outputs and its last checkpoint.\n\n"
    "exit codes: 0 outputs written (converged, or stopped by the iteration or time budget or\n"
    "Ctrl-C: see report.json), 2 usage error, 3 invalid input, 4 file not readable or writable,\n"
    "5 the start could not be deployed or the optimizer failed (outputs written for the best\n"
    "design when there is one), 6 internal error.\n";

const cs_cli_option cs_optimize_options[] = {
    [O_OUTPUT] = {"output", 'o', true},       [O_TARGET] = {"target", 0, true},
    [O_ANGLE] = {"angle", 0, true},           [O_FIX] = {"fix-angle", 0, false},
    [O_MAXIT] = {"max-iterations", 0, true},  [O_TIME] = {"time-limit", 0, true},
    [O_FTOL] = {"ftol", 0, true},             [O_GTOL] = {"gtol", 0, true},
    [O_XTOL] = {"xtol", 0, true},             [O_EQIT] = {"equilibrium-iterations", 0, true},
    [O_RESUME] = {"resume", 0, false},        [O_METHOD] = {"method", 0, true},
    [O_WT] = {"w-target", 0, true},           [O_WF] = {"w-fairness", 0, true},
    [O_WK] = {"w-curvature", 0, true},        [O_WB] = {"boundary-weight", 0, true},
    [O_MINANG] = {"min-angle", 0, true},      [O_NOMIN] = {"no-min-angle", 0, false},
    [O_UP] = {"up", 0, false},                [O_DOWN] = {"down", 0, false},
    [O_HVP] = {"hvp", 0, false},              [O_NOSYM] = {"no-symmetry", 0, false},
    [O_MAXSTRESS] = {"max-stress", 0, true}, [O_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

bool cs_optimize_option(const char *c, int k, const char *v, cs_optimize_args *a)
{
    switch (k) {
    case O_OUTPUT: a->outdir = v; return true;
    case O_TARGET: a->target = v; return true;
    case O_ANGLE: return cs_cli_number(c, "angle", v, 0, 180, true, &a->angle);
    case O_FIX: a->fix_angle = true; return true;
    case O_MAXIT: return cs_cli_int(c, "max-iterations", v, 0, 1000000, &a->max_iterations);
    case O_TIME: return cs_cli_positive(c, "time-limit", v, &a->time_limit);
    case O_FTOL: return cs_cli_number(c, "ftol", v, 0, 1, false, &a->ftol);
    case O_GTOL: return cs_cli_number(c, "gtol", v, 0, 1e10, true, &a->gtol);
    case O_XTOL: return cs_cli_number(c, "xtol", v, 0, 1, false, &a->xtol);
    case O_EQIT: return cs_cli_int(c, "equilibrium-iterations", v, 1, 100000, &a->equilibrium_iterations);
    case O_RESUME: a->resume = true; return true;
    case O_METHOD:
        if (cs_opt_method_from_name(v, &a->method)) return true;
        cs_cli_usage_error(c, "option '--method': '%s' is not newton-cg, ipopt or slsqp", v);
        return false;
    case O_WT: return cs_cli_number(c, "w-target", v, 0, 1e12, false, &a->w_target);
    case O_WF: return cs_cli_number(c, "w-fairness", v, 0, 1e12, false, &a->w_fairness);
    case O_WK: return cs_cli_number(c, "w-curvature", v, 0, 1e12, false, &a->w_curvature);
    case O_WB: return cs_cli_number(c, "boundary-weight", v, 0, 1e6, false, &a->boundary_weight);
    case O_MINANG: return cs_cli_number(c, "min-angle", v, 0, 90, true, &a->min_angle);
    case O_NOMIN: a->no_min_angle = true; return true;
    case O_HVP: a->hvp = true; return true;
    case O_NOSYM: a->no_symmetry = true; return true;
    case O_MAXSTRESS: return cs_cli_number(c, "max-stress", v, 0, 100, true, &a->max_stress);
    case O_UP:
    case O_DOWN:
        if (a->direction) {
            cs_cli_usage_error(c, "give at most one of '--up' and '--down'");
            return false;
        }
        a->direction = k == O_UP ? 1 : -1;
        return true;
    }
    return false;
}

static int cs_optimize_parse(int argc, char **argv, cs_optimize_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "optimize", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, cs_optimize_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == O_HELP) {
            fputs(cs_optimize_help, stdout);
            return -1;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a->input) return cs_cli_usage_error("optimize", "unexpected argument '%s'", value);
            a->input = value;
        } else if (!cs_optimize_option("optimize", k, value, a)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a->input) return cs_cli_usage_error("optimize", "missing the design file");
    if (!a->target) return cs_cli_usage_error("optimize", "missing the target (--target SURFACE.obj or OTHER.json)");
    if (!a->outdir) return cs_cli_usage_error("optimize", "missing the output directory (-o DIR)");
    if (a->resume && a->method != CS_OPT_NEWTON_CG)
        return cs_cli_usage_error("optimize", "'--resume' continues Newton-CG runs only");
    if (a->no_min_angle && !isnan(a->min_angle))
        return cs_cli_usage_error("optimize", "give at most one of '--min-angle' and '--no-min-angle'");
    const cs_cli_file files[] = {{a->input, "design", false}, {a->target, "--target", false}};
    if (!cs_cli_distinct("optimize", 2, files)) return CS_EXIT_USAGE;
    return CS_EXIT_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Interruption: the first SIGINT / SIGTERM asks the run to stop after its iteration. */

static volatile sig_atomic_t cs_optimize_interrupted = 0;

static void cs_optimize_on_signal(int sig)
{
    cs_optimize_interrupted = 1;
    signal(sig, SIG_DFL); /* a second one ends the process */
}

/* ---------------------------------------------------------------------------------- */
/* The run */

enum { OUT_DESIGN, OUT_REPORT, OUT_MD, OUT_HISTORY, OUT_PLOT, OUT_IDEV, OUT_ISTRESS, OUT_ODEV, OUT_OSTRESS,
       OUT_SVG, OUT_DXF, OUT_CSV, OUT_DEP_OBJ, OUT_DEP_DXF, OUT_DEP_GLB, OUT_JOINTS, OUT_CHECKPOINT, OUT_DEPLOYED,
       OUT_COUNT };
_Static_assert((int)OUT_COUNT == (int)CS_OPTIMIZE_NOUTPUTS, "the outputs' count in pipeline.h");
const char *const cs_optimize_outputs[OUT_COUNT + 1] = {
    "optimized.json", "report.json", "report.md", "history.csv", "objective.png", "initial_deviation.png",
    "initial_stress.png", "optimized_deviation.png", "optimized_stress.png", "cut.svg", "cut.dxf", "beams.csv",
    "deployed.obj", "deployed.dxf", "deployed.glb", "joints.csv", "checkpoint.bin", "deployed.json", NULL};

typedef struct cs_optimize_run {
    const cs_optimize_args *a;
    cs_design_file *file;
    cs_linkage_file *lfile, *tfile;
    cs_linkage *lk, *tlk;
    cs_trimesh *mesh;
    double *positions, *weights; /* target joints (3 nj) or NULL; per-joint weights (nj) */
    cs_target *target;
    cs_design_optimizer *opt;
    cs_atomic_dir *out;
    char *checkpoint; /* OUTDIR/checkpoint.bin */
    char *ckpt;       /* its contents for --resume */
    size_t ckpt_size;
    cs_opt_measure initial, final;
    cs_design_optimize_def def; /* the run's options (make_def) */
    double alpha;
    bool measured_initial;
    cs_cli_progress prog; /* the Newton iterations of long solves, on a terminal */
} cs_optimize_run;

static int fail(cs_status st, const char *prefix, const cs_error *err)
{
    if (prefix) cs_cli_error("%s: %s", prefix, err->message);
    else cs_cli_error("%s", err->message);
    return cs_cli_exit_code(st < 0 ? st : CS_ERR_INVALID);
}

/* Deploy lk from its accepted state to the average angle goal as the design optimization's start
 * deployment does (the bump branching with perturbation p). */
static cs_status deploy_linkage(cs_linkage *lk, double goal, int64_t steps, double p, cs_error *err)
{
    cs_deploy_def dd = cs_deploy_def_default();
    dd.target_angle = goal, dd.steps = steps, dd.perturbation = p;
    dd.branching = CS_DEPLOY_BRANCH_BUMP;
    double *q = cs_malloc(sizeof(double) * (size_t)cs_linkage_nvars(lk));
    if (!q) return cs_error_set(err, CS_ERR_NOMEM, "optimize: out of memory");
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)cs_linkage_nvars(lk));
    cs_status st = cs_linkage_deploy(lk, q, &dd, NULL, err);
    cs_free(q);
    return st;
}

/* The joints of a linkage file's deployed state: its saved state, else deployed with its settings. */
static int target_joints(cs_optimize_run *r, int64_t nj, cs_error *err)
{
    const char *path = r->a->target;
    if (!(r->tfile = cs_design_or_linkage_load(path, err))) return fail(err->status, NULL, err);
    if (!(r->tlk = cs_linkage_file_create(r->tfile, err))) return fail(err->status, path, err);
    if (cs_linkage_njoints(r->tlk) != nj) {
        cs_cli_error("%s: the target has %lld joints, the design %lld: a target linkage must have the same joints",
                     path, (long long)cs_linkage_njoints(r->tlk), (long long)nj);
        return CS_EXIT_INPUT;
    }
    if (!cs_linkage_file_has_state(r->tfile)) {
        cs_linkage_deployment dep = cs_linkage_file_deployment(r->tfile);
        int64_t ia = cs_linkage_average_angle_index(r->tlk);
        double start = cs_linkage_state(r->tlk)[ia], goal = isnan(dep.angle) ? start + dep.delta : dep.angle;
        if (!isfinite(goal)) {
            cs_cli_error("%s: the target file has neither a saved state nor a deployment angle", path);
            return CS_EXIT_INPUT;
        }
        cs_status st = deploy_linkage(r->tlk, goal, dep.steps, dep.perturbation, err);
        if (st != CS_OK) {
            cs_cli_error("%s: deploying the target: %s", path, err->message);
            return st < 0 ? cs_cli_exit_code(st) : CS_EXIT_NOT_CONVERGED;
        }
        fprintf(stderr, "optimize: target %s deployed to %.4g deg\n", path, goal / CS_DEG);
    }
    if (isnan(r->alpha)) r->alpha = cs_linkage_state(r->tlk)[cs_linkage_average_angle_index(r->tlk)];
    r->positions = cs_malloc(sizeof(double) * (size_t)(3 * nj));
    if (!r->positions) return CS_EXIT_INTERNAL;
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 3; ++c)
            r->positions[3 * j + c] = cs_linkage_state(r->tlk)[cs_linkage_joint_var(r->tlk, j) + CS_LINKAGE_P + c];
    return CS_EXIT_OK;
}

/* Per-joint target weights: the design's, the boundary joints scaled by --boundary-weight. */
static int joint_weights(cs_optimize_run *r, int64_t nj)
{
    const cs_design *d = cs_design_file_design(r->file);
    const double *w = cs_design_file_target_weights(r->file);
    r->weights = cs_malloc(sizeof(double) * (size_t)nj);
    if (!r->weights) return CS_EXIT_INTERNAL;
    double sum = 0;
    for (int64_t node = 0; node < cs_design_nnodes(d); ++node) {
        int64_t j = cs_design_node_joint(d, node);
        if (j < 0) continue;
        r->weights[j] = w[node] * (cs_design_file_boundary_node(r->file, node) ? r->a->boundary_weight : 1);
        sum += r->weights[j];
    }
    if (!(sum > 0)) {
        cs_cli_error("%s: every joint has target weight 0 (target_weights, --boundary-weight)", r->a->input);
        return CS_EXIT_INPUT;
    }
    return CS_EXIT_OK;
}

static int load_inputs(cs_optimize_run *r, cs_error *err)
{
    const cs_optimize_args *a = r->a;
    if (!(r->file = cs_design_file_load(a->input, err))) return fail(err->status, NULL, err);
    if (a->max_stress > 0 && !isfinite(cs_design_file_yield_stress(r->file)))
        return cs_cli_usage_error("optimize", "'--max-stress' needs the yield stress of the design's material "
                                  "(\"yield_stress\" in its entry of %s's \"materials\")", a->input);
    if (!(r->lfile = cs_design_file_linkage(r->file, err))) return fail(err->status, a->input, err);
    if (!(r->lk = cs_linkage_file_create(r->lfile, err))) return fail(err->status, a->input, err);
    int64_t nj = cs_linkage_njoints(r->lk);
    r->alpha = isnan(a->angle) ? NAN : a->angle * CS_DEG;
    cs_linkage_deployment dep = cs_linkage_file_deployment(r->lfile);
    if (isnan(r->alpha) && !isnan(dep.angle)) r->alpha = dep.angle;
    if (isnan(r->alpha) && !isnan(dep.delta))
        r->alpha = cs_linkage_state(r->lk)[cs_linkage_average_angle_index(r->lk)] + dep.delta;
    int code = joint_weights(r, nj);
    if (code != CS_EXIT_OK) return code;
    cs_target_def td = cs_target_def_default();
    td.length_scale = 1, td.njoints = nj;
    if (r->mesh || cs_cli_ends_with(a->target, ".obj") || cs_cli_ends_with(a->target, ".ply")) {
        if (!r->mesh && !(r->mesh = cs_trimesh_load(a->target, NULL, err))) return fail(err->status, NULL, err);
        td.mesh = r->mesh, td.surface_weights = r->weights;
    } else {
        if ((code = target_joints(r, nj, err)) != CS_EXIT_OK) return code;
        td.positions = r->positions, td.position_weights = r->weights;
    }
    if (!(isfinite(r->alpha) && r->alpha > 0 && r->alpha < CS_PI)) {
        cs_cli_error("%s: no deployed angle: give --angle DEG (the design has no deployment angle%s)", a->input,
                     r->mesh ? "" : " and neither has the target");
        return isnan(r->alpha) ? CS_EXIT_USAGE : CS_EXIT_INPUT;
    }
    if (!(r->target = cs_target_create(&td, err))) return fail(err->status, a->target, err);
    return CS_EXIT_OK;
}

/* The side the start deployment buckles to: --up/--down or the design's perturbation as `deploy`
 * takes them, else towards the target (the side of the flat plane holding the middle of its
 * box, or the mean height of its joints). */
static double start_perturbation(const cs_optimize_run *r)
{
    double p = cs_linkage_file_perturbation(r->lfile, r->a->direction);
    if (p != 0) return p;
    const cs_linkage_def *ld = cs_linkage_file_def(r->lfile);
    double zc = 0, tz = 0;
    for (int64_t j = 0; j < ld->njoints; ++j) zc += ld->joint_positions[3 * j + 2] / (double)ld->njoints;
    if (r->mesh) {
        double mlo[3], mhi[3];
        cs_trimesh_bbox(r->mesh, mlo, mhi);
        tz = 0.5 * (mlo[2] + mhi[2]);
    } else {
        for (int64_t j = 0; j < ld->njoints; ++j) tz += r->positions[3 * j + 2] / (double)ld->njoints;
    }
    return cs_linkage_file_perturbation(r->lfile, tz >= zc ? 1 : -1);
}

static void progress(cs_optimize_run *r, const cs_design_optimize_row *row)
{
    cs_cli_progress_clear(&r->prog);
    cs_cli_progress_prefix(&r->prog, "optimize: iteration %lld", (long long)row->iteration + 1);
    fprintf(stderr, "optimize: iteration %lld: J %.6g (E/E0 %.4g, target %.4g, reg %.3g), angle constraint %+.3g deg, "
            "alpha %.3f deg, step %.3g, %lld solves (%lld Newton), %.1f s\n", (long long)row->iteration,
            row->objective, row->energy_term, row->target_term, row->regularization, row->constraint / CS_DEG,
            row->alpha / CS_DEG, row->step, (long long)row->evaluations, (long long)row->newton_iterations,
            row->seconds);
}

static bool on_iteration(void *ctx, const cs_design_optimize_row *row)
{
    cs_optimize_run *r = ctx;
    progress(r, row);
    if (r->a->method == CS_OPT_NEWTON_CG) {
        unsigned char *buf = NULL;
        size_t size = 0;
        cs_error err;
        if (cs_design_optimizer_save(r->opt, &buf, &size, &err) != CS_OK ||
            cs_write_file_atomic(r->checkpoint, buf, size, &err) != CS_OK)
            cs_cli_error("warning: checkpoint not written: %s", err.message);
        cs_free(buf);
    }
    if (cs_optimize_interrupted) fprintf(stderr, "optimize: interrupted: stopping after this iteration\n");
    return !cs_optimize_interrupted;
}

static cs_design_optimize_def make_def(cs_optimize_run *r)
{
    const cs_optimize_args *a = r->a;
    cs_design_optimize_def d = cs_design_optimize_def_default();
    d.problem.w_target = a->w_target;
    d.problem.deploy.perturbation = start_perturbation(r); /* the bump of the library's default branching */
    d.optimizer.method = a->method;
    d.optimizer.max_iterations = a->max_iterations;
    d.optimizer.time_limit = a->time_limit;
    d.optimizer.ftol_rel = a->ftol;
    d.optimizer.gtol = a->gtol;
    d.optimizer.xtol = a->xtol;
    d.problem.newton.max_iter = a->equilibrium_iterations;
    d.w_fairness = a->w_fairness, d.w_curvature = a->w_curvature;
    d.min_angle = !a->no_min_angle;
    if (!isnan(a->min_angle)) d.angle.epsilon = a->min_angle * CS_DEG;
    d.fix_alpha = a->fix_angle;
    d.hessian_products = a->hvp; /* L-BFGS by default: measured faster on the examples (docs/optimize.md) */
    d.symmetry = a->no_symmetry ? NULL : cs_design_file_symmetry(r->file);
    d.max_stress_fraction = a->max_stress;
    d.yield_stress = cs_design_file_yield_stress(r->file), d.stress_materials = cs_linkage_file_stress(r->lfile);
    d.on_iteration = on_iteration, d.ctx = r;
    d.problem.newton.iteration = d.problem.deploy.newton.iteration = cs_cli_progress_newton;
    d.problem.newton.iteration_ctx = d.problem.deploy.newton.iteration_ctx = &r->prog;
    return d;
}

static cs_status measure(cs_optimize_run *r, cs_opt_measure *m, const cs_design_opt_eval *ev, const double *q,
                         cs_error *err)
{
    cs_design_opt *p = cs_design_optimizer_problem(r->opt);
    cs_status st = cs_opt_measure_state(cs_design_opt_linkage(p), r->target, r->mesh,
                                        cs_design_opt_length(p), cs_linkage_file_stress(r->lfile), m, err);
    if (st != CS_OK) return st;
    m->ev = *ev;
    double *ang = cs_malloc(sizeof(double) * (size_t)cs_design_njoints(cs_design_file_design(r->file)));
    if (!ang) return cs_error_set(err, CS_ERR_NOMEM, "optimize: out of memory");
    st = cs_flat_angles(cs_design_file_design(r->file), q, ang, err);
    m->min_flat_angle = INFINITY;
    for (int64_t j = 0; st == CS_OK && j < cs_design_njoints(cs_design_file_design(r->file)); ++j)
        m->min_flat_angle = fmin(m->min_flat_angle, ang[j]);
    cs_free(ang);
    return st;
}

/* The start: its measures and pictures, while the linkage holds its equilibrium. */
static cs_status measure_initial(cs_optimize_run *r, cs_error *err)
{
    int64_t n;
    const cs_design_optimize_row *row = cs_design_optimizer_history(r->opt, &n);
    cs_design_opt_eval ev = {.objective = row[0].objective, .energy = row[0].energy,
                             .energy_term = row[0].energy_term, .target_term = row[0].target_term,
                             .regularization = row[0].regularization};
    cs_status st = measure(r, &r->initial, &ev, cs_design_file_q(r->file), err);
    r->measured_initial = st == CS_OK;
    if (st == CS_OK)
        st = cs_opt_pictures(cs_design_opt_linkage(cs_design_optimizer_problem(r->opt)), &r->initial, "initial",
                             cs_atomic_dir_file(r->out, OUT_IDEV), cs_atomic_dir_file(r->out, OUT_ISTRESS), err);
    return st;
}

static cs_status write_cut(cs_optimize_run *r, const double *q, cs_error *err)
{
    cs_cut_source src = {cs_design_file_def(r->file), q, cs_design_file_families(r->file),
                         cs_design_file_beam_width(r->file)};
    cs_cut_layout l;
    cs_status st = cs_cut_build(&src, NULL, &l, err);
    if (st != CS_OK) return st;
    st = cs_cut_write_svg(&l, cs_atomic_dir_file(r->out, OUT_SVG), err);
    if (st == CS_OK) st = cs_cut_write_dxf(&l, cs_atomic_dir_file(r->out, OUT_DXF), err);
    if (st == CS_OK) st = cs_cut_write_csv(&l, cs_atomic_dir_file(r->out, OUT_CSV), err);
    cs_cut_free(&l);
    return st;
}

/* The CAD exports of a deployed state (deployed.obj, .dxf, .glb, joints.csv), as cshell deploy
 * writes them. */
static cs_status export_state(cs_optimize_run *r, cs_linkage *lk, const cs_section *sec, const double *vm,
                              cs_error *err)
{
    return cs_deployed_export(lk, sec, vm, cs_atomic_dir_file(r->out, OUT_DEP_OBJ),
                              cs_atomic_dir_file(r->out, OUT_DEP_DXF), cs_atomic_dir_file(r->out, OUT_DEP_GLB),
                              cs_atomic_dir_file(r->out, OUT_JOINTS), err);
}

/* deployed.json and the CAD exports: the optimized design (read back from its output) deployed
 * to the final angle, as `cshell deploy optimized.json --angle A` would, so that every deployed.*
 * file describes that one state. When that deployment fails, deployed.json is left out (a
 * warning) and the exports are of the optimizer's equilibrium (the state the report measures). */
static cs_status write_deployed(cs_optimize_run *r, cs_error *err)
{
    cs_error e;
    cs_error_clear(&e);
    const char *path = cs_atomic_dir_file(r->out, OUT_DESIGN);
    cs_design_file *f = cs_design_file_load(path, &e);
    cs_linkage_file *lf = f ? cs_design_file_linkage(f, &e) : NULL;
    cs_linkage *lk = lf ? cs_linkage_file_create(lf, &e) : NULL;
    cs_status st = lk ? deploy_linkage(lk, r->final.alpha, cs_linkage_file_deployment(lf).steps,
                                       r->def.problem.deploy.perturbation, &e) : e.status;
    if (st == CS_OK) st = cs_linkage_file_write(lf, lk, NULL, cs_atomic_dir_file(r->out, OUT_DEPLOYED), &e);
    double *vm = st == CS_OK ? cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(lk)) : NULL;
    if (st == CS_OK && !vm) st = cs_error_set(&e, CS_ERR_NOMEM, "out of memory");
    if (st == CS_OK) st = cs_linkage_von_mises(lk, cs_linkage_state(lk), cs_linkage_file_stress(lf), vm, NULL, &e);
    cs_status out;
    if (st == CS_OK) {
        out = export_state(r, lk, cs_linkage_file_section(lf), vm, err);
    } else {
        cs_cli_error("warning: %s not written: %s", cs_optimize_outputs[OUT_DEPLOYED], e.message);
        out = export_state(r, cs_design_opt_linkage(cs_design_optimizer_problem(r->opt)),
                           cs_linkage_file_section(r->lfile), r->final.vertex_stress, err);
    }
    cs_free(vm);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&lf);
    cs_design_file_destroy(&f);
    return out;
}

/* Every output of a finished run (the best design), then OUTDIR swapped in. */
static cs_status write_outputs(cs_optimize_run *r, const cs_opt_report *rep, cs_error *err)
{
    const cs_optimize_args *a = r->a;
    cs_design_opt_eval ev;
    cs_status st = cs_design_optimizer_settle(r->opt, &ev, err);
    const double *q = cs_design_optimizer_best_q(r->opt);
    if (st == CS_OK) st = measure(r, &r->final, &ev, q, err);
    if (st != CS_OK) return st;
    cs_design_opt *p = cs_design_optimizer_problem(r->opt);
    int64_t n;
    const cs_design_optimize_row *rows = cs_design_optimizer_history(r->opt, &n);
    st = cs_design_file_write_q(r->file, q, cs_atomic_dir_file(r->out, OUT_DESIGN), err);
    const cs_design_optimize_def *d = &r->def;
    cs_opt_summary s = {a->label ? a->label : a->input, a->target, cs_opt_method_name(a->method), cs_opt_status_name(rep->status),
                        rep->message, rep->iterations, n ? rows[n - 1].evaluations : 0, rep->failed_evaluations,
                        n ? rows[n - 1].newton_iterations : 0, rep->seconds, cs_design_opt_length(p),
                        cs_design_opt_energy0(p), a->w_target, a->w_fairness, a->w_curvature, d->problem.attraction,
                        d->min_angle ? d->angle.epsilon : NAN, cs_design_file_yield_stress(r->file), &r->initial,
                        &r->final, d->max_stress_fraction > 0 ? d->max_stress_fraction : NAN, d->stress_exponent};
    char *table = NULL;
    if (st == CS_OK) st = cs_opt_write_report_json(cs_atomic_dir_file(r->out, OUT_REPORT), &s, err);
    if (st == CS_OK) st = cs_opt_write_report_md(cs_atomic_dir_file(r->out, OUT_MD), &s, &table, err);
    if (st == CS_OK) st = cs_opt_write_history(cs_atomic_dir_file(r->out, OUT_HISTORY), rows, n, err);
    if (st == CS_OK) st = cs_opt_write_plot(cs_atomic_dir_file(r->out, OUT_PLOT), rows, n, err);
    if (st == CS_OK)
        st = cs_opt_pictures(cs_design_opt_linkage(p), &r->final, "optimized", cs_atomic_dir_file(r->out, OUT_ODEV),
                             cs_atomic_dir_file(r->out, OUT_OSTRESS), err);
    if (st == CS_OK) st = write_cut(r, q, err);
    if (st == CS_OK) st = write_deployed(r, err);
    if (st == CS_OK) {
        unsigned char *buf = NULL;
        size_t size = 0;
        if (a->method == CS_OPT_NEWTON_CG) st = cs_design_optimizer_save(r->opt, &buf, &size, err);
        if (st == CS_OK) st = cs_write_file_atomic(cs_atomic_dir_file(r->out, OUT_CHECKPOINT), buf ? buf : (void *)"",
                                                    size, err);
        cs_free(buf);
    }
    if (st == CS_OK) st = cs_atomic_dir_commit(&r->out, err);
    if (st == CS_OK && table) fprintf(stderr, "%s", table);
    cs_free(table);
    return st;
}

/* The checkpoint of --resume, read before the (long) start so that a missing one fails at once. */
static int read_checkpoint(cs_optimize_run *r, cs_error *err)
{
    if (!(r->ckpt = cs_read_file(r->checkpoint, &r->ckpt_size, err))) {
        cs_cli_error("optimize: --resume: %s", err->message);
        return cs_cli_exit_code(err->status);
    }
    return CS_EXIT_OK;
}

static int resume(cs_optimize_run *r, cs_error *err)
{
    cs_status st = cs_design_optimizer_load(r->opt, (const unsigned char *)r->ckpt, r->ckpt_size, err);
    if (st != CS_OK) return fail(st, r->checkpoint, err);
    int64_t n;
    const cs_design_optimize_row *rows = cs_design_optimizer_history(r->opt, &n);
    fprintf(stderr, "optimize: resuming after iteration %lld (J %.6g)\n", (long long)rows[n - 1].iteration,
            rows[n - 1].objective);
    return CS_EXIT_OK;
}

static int go(cs_optimize_run *r, cs_error *err)
{
    const cs_optimize_args *a = r->a;
    int code = load_inputs(r, err);
    if (code != CS_EXIT_OK) return code;
    if (!r->out && !(r->out = cs_atomic_dir_open(a->outdir, cs_optimize_outputs, err))) return fail(err->status, NULL, err);
    /* the checkpoint lives in OUTDIR itself during the run (the outputs are staged beside it) */
    if (mkdir(a->outdir, 0777) != 0 && errno != EEXIST) {
        cs_cli_error("%s: cannot create the output directory: %s", a->outdir, strerror(errno));
        return CS_EXIT_IO;
    }
    size_t len = strlen(a->outdir) + 32;
    if (!(r->checkpoint = cs_malloc(len))) return CS_EXIT_INTERNAL;
    snprintf(r->checkpoint, len, "%s/%s", a->outdir, cs_optimize_outputs[OUT_CHECKPOINT]);
    if (a->resume && (code = read_checkpoint(r, err)) != CS_EXIT_OK) return code;
    r->def = make_def(r);
    cs_joint_potential pot = cs_target_joint_potential(r->target);
    fprintf(stderr, "optimize: %s: %lld design variables, %lld joints, start deployment to %.4g deg\n",
            a->label ? a->label : a->input,
            (long long)cs_design_nvars(cs_design_file_design(r->file)), (long long)cs_linkage_njoints(r->lk),
            r->alpha / CS_DEG);
    if (r->def.symmetry)
        fprintf(stderr, "optimize: %lld-fold symmetry: %lld variables vary one copy\n",
                (long long)cs_design_symmetry_ncopies(r->def.symmetry),
                (long long)cs_design_symmetry_nvars(r->def.symmetry));
    r->opt = cs_design_optimizer_create(cs_design_file_design(r->file), cs_design_file_q(r->file), r->lk, r->alpha,
                                        &pot, &r->def, err);
    if (!r->opt) {
        cs_cli_error("%s: %s", a->input, err->message);
        return err->status == CS_NOT_CONVERGED ? CS_EXIT_NOT_CONVERGED : cs_cli_exit_code(err->status);
    }
    cs_status st = measure_initial(r, err);
    if (st != CS_OK) return fail(st, a->input, err);
    int64_t n;
    if (a->resume && (code = resume(r, err)) != CS_EXIT_OK) return code;
    if (!a->resume) progress(r, cs_design_optimizer_history(r->opt, &n));
    signal(SIGINT, cs_optimize_on_signal);
    signal(SIGTERM, cs_optimize_on_signal);
    cs_opt_report rep;
    memset(&rep, 0, sizeof rep);
    st = cs_design_optimizer_run(r->opt, &rep, err);
    if (st < 0 && rep.status != CS_OPT_ERROR) return fail(st, a->input, err);
    if (rep.status == CS_OPT_STOPPED && cs_optimize_interrupted) snprintf(rep.message, sizeof rep.message, "interrupted");
    fprintf(stderr, "optimize: %s: %s\n", cs_opt_status_name(rep.status), rep.message);
    cs_error e2;
    cs_error_clear(&e2);
    if ((st = write_outputs(r, &rep, &e2)) != CS_OK) return fail(st, NULL, &e2);
    fprintf(stderr, "optimize: outputs written to %s\n", a->outdir);
    bool ok = rep.status == CS_OPT_CONVERGED || rep.status == CS_OPT_MAX_ITERATIONS ||
              rep.status == CS_OPT_TIME_LIMIT || rep.status == CS_OPT_STOPPED;
    if (rep.status == CS_OPT_ERROR) return CS_EXIT_INTERNAL;
    return ok ? CS_EXIT_OK : CS_EXIT_NOT_CONVERGED;
}

cs_optimize_args cs_optimize_args_default(void)
{
    const cs_design_optimize_def dd = cs_design_optimize_def_default(); /* the library's defaults */
    cs_optimize_args a = {.angle = NAN, .max_iterations = (int)dd.optimizer.max_iterations,
                          .ftol = dd.optimizer.ftol_rel, .gtol = dd.optimizer.gtol, .xtol = dd.optimizer.xtol,
                          .equilibrium_iterations = dd.problem.newton.max_iter,
                          .method = dd.optimizer.method, .w_target = dd.problem.w_target, .w_fairness = dd.w_fairness,
                          .w_curvature = dd.w_curvature, .boundary_weight = 1, .min_angle = NAN,
                          .max_stress = dd.max_stress_fraction};
    return a;
}

int cs_optimize_execute(const cs_optimize_args *a, cs_trimesh *mesh, cs_atomic_dir **out)
{
    cs_error err;
    cs_error_clear(&err);
    cs_optimize_run r;
    memset(&r, 0, sizeof r);
    r.a = a, r.mesh = mesh, r.out = *out;
    cs_cli_progress_init(&r.prog);
    cs_cli_progress_prefix(&r.prog, "optimize: start deployment");
    int code = go(&r, &err);
    cs_cli_progress_clear(&r.prog);
    *out = r.out;
    if (r.measured_initial) cs_opt_measure_free(&r.initial);
    cs_opt_measure_free(&r.final);
    cs_design_optimizer_destroy(&r.opt);
    cs_target_destroy(&r.target);
    cs_trimesh_destroy(&r.mesh);
    cs_linkage_destroy(&r.tlk);
    cs_linkage_destroy(&r.lk);
    cs_linkage_file_destroy(&r.tfile);
    cs_linkage_file_destroy(&r.lfile);
    cs_design_file_destroy(&r.file);
    cs_free(r.positions), cs_free(r.weights), cs_free(r.checkpoint), cs_free(r.ckpt);
    return code;
}

int cs_cmd_optimize(int argc, char **argv)
{
    cs_optimize_args a = cs_optimize_args_default();
    int code = cs_optimize_parse(argc, argv, &a);
    if (code == -1) return CS_EXIT_OK;
    if (code != CS_EXIT_OK) return code;
    cs_atomic_dir *out = NULL;
    code = cs_optimize_execute(&a, NULL, &out);
    cs_atomic_dir_abort(&out);
    return code;
}
