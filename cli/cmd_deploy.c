/* `cshell deploy`: load a linkage (cshell.linkage/1 or an OBJ line graph with an ElasticRods
 * cross-section), deploy it by continuation in the average opening angle or by shortening its
 * cables, and write the deployed linkage with its state, the per-step table, swept solids and
 * pictures (docs/cli.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cshell/cables_format.h"
#include "cshell/deploy.h"
#include "cshell/deployed_export.h"
#include "cshell/design_format.h"
#include "cshell/linkage_format.h"
#include "cshell/linkage_picture.h"
#include "cshell/mesh_export.h"
#include "cshell/plot.h"
#include "analyze_report.h"
#include "commands.h"

static const char cs_deploy_help[] =
    "usage: cshell deploy LINKAGE.json|DESIGN.json|LINKAGE.obj [--angle DEG | --delta DEG] -o OUTDIR [options]\n\n"
    "Deploy a linkage by opening its joints: continuation in the average opening angle of the\n"
    "actuated joints, one Newton solve per step (thesis 3.4). The linkage is a cshell.linkage/1\n"
    "file (a saved state, e.g. a previous deployed.json, is continued from) or an OBJ line graph\n"
    "with --section, or a design (cshell.design/1: its flat linkage). One progress line per step\n"
    "goes to stderr.\n\n"
    "options:\n"
    "  -o, --output DIR    output directory (created): deployed.json, deployment.csv,\n"
    "                      deployed.obj (named beam groups, centrelines, joints),\n"
    "                      deployed.ply, deployed.dxf, deployed.glb, joints.csv,\n"
    "                      flat.png, deployed.png, deployment.png\n"
    "      --angle DEG     target average opening angle, in (0, 180)\n"
    "      --delta DEG     change of the average opening angle (either one; default: the\n"
    "                      file's deployment settings)\n"
    "      --shorten F     deploy by the cables instead: shorten every cable's rest length by\n"
    "                      the fraction F in (0, 1), the average angle free (thesis 6.1; default:\n"
    "                      the file's deployment shortening when no angle is given)\n"
    "      --cables FILE   the cables (cshell.cables/1), replacing the linkage file's own\n"
    "      --steps K       output states: the equilibria at K evenly spaced angles, one\n"
    "                      progress line and CSV row each (default: the file's, else 40)\n"
    "      --stepping fixed|adaptive\n"
    "                      one solver step per output state (default), or solver steps that\n"
    "                      grow where the path is smooth and shrink at buckling and\n"
    "                      snap-through\n"
    "      --outputs interpolated|exact\n"
    "                      adaptive stepping's output states: interpolated between the\n"
    "                      solver steps, which pass the output angles (default), or solved\n"
    "                      there, each output angle a solver step's end\n"
    "      --up, --down    buckle the interior up (+z) or down: the perturbation of the file,\n"
    "                      or 1/1000 of the joints' extent when it has none, with this sign\n"
    "                      (default: the file's perturbation; none = the side of lower energy)\n"
    "      --branching eigen|bump\n"
    "                      how a critical point (a flat state that must buckle, a bifurcation)\n"
    "                      is passed: along the critical eigenvector of the reduced Hessian,\n"
    "                      both sides tried unless --up or --down (default), or along the\n"
    "                      perturbation's bump (stays symmetric without one)\n"
    "      --section FILE  ElasticRods cross-section JSON (young in MPa) for an OBJ input\n"
    "      --rest flat|straight\n"
    "                      rest state of the rods: 'flat' (the layout is stress-free, the\n"
    "                      default of linkage and design files) or 'straight' (straight strips,\n"
    "                      pre-stressed where they kink at joints; the default of OBJ inputs)\n"
    "      --no-rest-length-solve\n"
    "                      with straight rods, keep the layout's segment lengths instead of\n"
    "                      relaxing the assembled state by a rest-length solve first\n"
    "      --stacking sections|none\n"
    "                      rods of a joint on top of each other, sections touching (default),\n"
    "                      or both through the joint point\n"
    "      --views 1|3     deployed.png: one isometric view (default) or a sheet of the top,\n"
    "                      front and isometric views at one scale\n"
    "      --verbose       print one line per Newton iteration to stderr\n"
    "      --threads N     assemble the gradient and Hessian on N threads, in [1, 64] (default 1;\n"
    "                      the same steps and numbers for every N)\n"
    "  -h, --help          show this help\n\n"
    "OUTDIR is replaced as a whole (built beside it, swapped in at the end): it holds the\n"
    "complete previous outputs or the complete new ones, never a mix; other files in it are kept.\n\n"
    "exit codes: 0 success, 1 the final state is not stable (outputs written), 2 usage\n"
    "error, 3 invalid input (also a target angle outside (0, 180), --shorten without cables),\n"
    "4 file not readable or\n"
    "writable, 5 a step did not converge (outputs written for the last converged step),\n"
    "6 internal error.\n";

typedef struct cs_deploy_args {
    const char *input, *outdir, *section, *cables;
    double angle, delta; /* degrees, NAN when not given */
    double shorten;      /* cable actuation: the target shortening, NAN when not given */
    int steps;           /* 0 = the file's */
    int direction;       /* +1 up, -1 down, 0 the file's perturbation */
    bool verbose;
    int rest;            /* -1 the file's, else a cs_linkage_rest */
    int stacking;        /* -1 the file's, else a cs_linkage_stacking */
    bool no_rest_solve;
    int branching;       /* a cs_deploy_branching */
    int views;           /* deployed.png: 1 view or the 3-view sheet */
    int stepping;        /* a cs_deploy_stepping */
    int outputs;         /* -1 the default, 0 interpolated, 1 exact */
    int threads;         /* assembly threads (cs_linkage_set_threads) */
} cs_deploy_args;

enum { CS_OPT_OUTPUT, CS_OPT_ANGLE, CS_OPT_DELTA, CS_OPT_STEPS, CS_OPT_UP, CS_OPT_DOWN, CS_OPT_SECTION,
       CS_OPT_VERBOSE, CS_OPT_REST, CS_OPT_NO_REST_SOLVE, CS_OPT_STACKING, CS_OPT_BRANCHING, CS_OPT_VIEWS,
       CS_OPT_STEPPING, CS_OPT_SHORTEN, CS_OPT_CABLES, CS_OPT_OUTPUTS, CS_OPT_THREADS, CS_OPT_HELP };

static const cs_cli_option cs_deploy_options[] = {
    [CS_OPT_OUTPUT] = {"output", 'o', true},   [CS_OPT_ANGLE] = {"angle", 0, true},
    [CS_OPT_DELTA] = {"delta", 0, true},       [CS_OPT_STEPS] = {"steps", 0, true},
    [CS_OPT_UP] = {"up", 0, false},            [CS_OPT_DOWN] = {"down", 0, false},
    [CS_OPT_SECTION] = {"section", 0, true},   [CS_OPT_VERBOSE] = {"verbose", 0, false},
    [CS_OPT_REST] = {"rest", 0, true},         [CS_OPT_NO_REST_SOLVE] = {"no-rest-length-solve", 0, false},
    [CS_OPT_STACKING] = {"stacking", 0, true}, [CS_OPT_BRANCHING] = {"branching", 0, true},
    [CS_OPT_VIEWS] = {"views", 0, true},       [CS_OPT_STEPPING] = {"stepping", 0, true},
    [CS_OPT_SHORTEN] = {"shorten", 0, true},   [CS_OPT_CABLES] = {"cables", 0, true},
    [CS_OPT_OUTPUTS] = {"outputs", 0, true},   [CS_OPT_THREADS] = {"threads", 0, true},
    [CS_OPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

/* One of two words: 0 for the first, 1 for the second. */
static bool cs_deploy_choice(const char *option, const char *arg, const char *w0, const char *w1, int *out)
{
    if (strcmp(arg, w0) == 0 || strcmp(arg, w1) == 0) {
        *out = strcmp(arg, w0) == 0 ? 0 : 1;
        return true;
    }
    cs_cli_usage_error("deploy", "option '--%s': '%s' is not '%s' or '%s'", option, arg, w0, w1);
    return false;
}

static bool cs_deploy_option(int k, const char *value, cs_deploy_args *a)
{
    switch (k) {
    case CS_OPT_OUTPUT: a->outdir = value; return true;
    case CS_OPT_ANGLE: return cs_cli_number("deploy", "angle", value, -INFINITY, INFINITY, false, &a->angle);
    case CS_OPT_DELTA: return cs_cli_number("deploy", "delta", value, -INFINITY, INFINITY, false, &a->delta);
    case CS_OPT_STEPS: return cs_cli_int("deploy", "steps", value, 1, 100000, &a->steps);
    case CS_OPT_THREADS: return cs_cli_int("deploy", "threads", value, 1, 64, &a->threads);
    case CS_OPT_UP:
    case CS_OPT_DOWN:
        if (a->direction != 0) { /* --up --down (each once: cs_cli_next refuses repeats) */
            cs_cli_usage_error("deploy", "give at most one of '--up' and '--down'");
            return false;
        }
        a->direction = k == CS_OPT_UP ? 1 : -1;
        return true;
    case CS_OPT_SECTION: a->section = value; return true;
    case CS_OPT_VERBOSE: a->verbose = true; return true;
    case CS_OPT_REST: return cs_deploy_choice("rest", value, "flat", "straight", &a->rest);
    case CS_OPT_NO_REST_SOLVE: a->no_rest_solve = true; return true;
    case CS_OPT_STACKING: return cs_deploy_choice("stacking", value, "sections", "none", &a->stacking);
    case CS_OPT_BRANCHING: return cs_deploy_choice("branching", value, "eigen", "bump", &a->branching);
    case CS_OPT_VIEWS:
        if (!cs_deploy_choice("views", value, "1", "3", &a->views)) return false;
        a->views = a->views ? 3 : 1;
        return true;
    case CS_OPT_STEPPING: return cs_deploy_choice("stepping", value, "adaptive", "fixed", &a->stepping);
    case CS_OPT_SHORTEN: return cs_cli_number("deploy", "shorten", value, 0, 1, true, &a->shorten);
    case CS_OPT_CABLES: a->cables = value; return true;
    case CS_OPT_OUTPUTS: return cs_deploy_choice("outputs", value, "interpolated", "exact", &a->outputs);
    }
    return false;
}

/* Parse the command line: CS_EXIT_OK to go on, -1 after --help, else a usage exit code. */
static int cs_deploy_parse(int argc, char **argv, cs_deploy_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "deploy", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, cs_deploy_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == CS_OPT_HELP) {
            fputs(cs_deploy_help, stdout);
            return -1;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a->input) return cs_cli_usage_error("deploy", "unexpected argument '%s'", value);
            a->input = value;
        } else if (!cs_deploy_option(k, value, a)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a->input) return cs_cli_usage_error("deploy", "missing the linkage or design file");
    if (!a->outdir) return cs_cli_usage_error("deploy", "missing the output directory (-o DIR)");
    if (!isnan(a->angle) && !isnan(a->delta)) return cs_cli_usage_error("deploy", "give at most one of '--angle' and '--delta'");
    if (!isnan(a->shorten) && (!isnan(a->angle) || !isnan(a->delta)))
        return cs_cli_usage_error("deploy", "'--shorten' deploys by the cables: give no '--angle' or '--delta' with it");
    bool obj = cs_cli_ends_with(a->input, ".obj");
    if (obj && !a->section)
        return cs_cli_usage_error("deploy", "an OBJ linkage needs its cross-section (--section FILE.json)");
    if (!obj && a->section)
        return cs_cli_usage_error("deploy", "'--section' is for OBJ inputs; a linkage or design file names its own sections");
    if (!isnan(a->angle) && !(a->angle > 0 && a->angle < 180)) {
        cs_cli_error("deploy: option '--angle': %g is outside (0, 180) degrees", a->angle);
        return CS_EXIT_INPUT;
    }
    return CS_EXIT_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Progress */

/* The cables per row of deployment.csv (row 0 the start state), read from the linkage at each
 * step's state. */
typedef struct cs_deploy_cables {
    int64_t n;                /* cables (0: none, the arrays unused) */
    double *s, *force;        /* K + 1 each: shortening s and ∂E/∂s (J) */
    double *tension;          /* (K + 1) x n (N) */
} cs_deploy_cables;

/* Row k of c from the linkage's accepted state. */
static void cs_deploy_cables_row(const cs_linkage *lk, cs_deploy_cables *c, int k)
{
    if (c->n == 0) return;
    const double *q = cs_linkage_state(lk);
    c->s[k] = cs_linkage_cable_shortening(lk);
    c->force[k] = cs_linkage_cable_shortening_force(lk, q);
    cs_linkage_cable_tensions(lk, q, c->tension + (size_t)k * (size_t)c->n);
}

/* The largest tension of row k. */
static double cs_deploy_cables_max(const cs_deploy_cables *c, int k)
{
    double m = 0;
    for (int64_t i = 0; i < c->n; ++i) m = fmax(m, c->tension[(size_t)k * (size_t)c->n + (size_t)i]);
    return m;
}

/* What the progress callback needs: the progress line, and the cables' rows. */
typedef struct cs_deploy_watch {
    cs_cli_progress prog;
    cs_linkage *lk;
    cs_deploy_cables *cables;
    cs_newton_report start; /* the start equilibrium's solve (cs_deploy_def.start_report) */
    char start_at[64];      /* where it is ("angle 10 deg"), for one line before the first step's; "" = said */
} cs_deploy_watch;

/* The start equilibrium's work, once, before the first step's line (its iterations are in no step's). */
static void cs_deploy_start_line(cs_deploy_watch *w)
{
    if (w->start.iterations <= 1 || !w->start_at[0]) return; /* at (one Newton step from) equilibrium: no news */
    fprintf(stderr, "deploy: equilibrium at the start %s: energy %.10g J, %d iterations (%d shifted), %s\n",
            w->start_at, w->start.energy, w->start.iterations, w->start.shifted_iterations,
            w->start.stable ? "stable" : "not stable");
    w->start_at[0] = '\0';
}

static bool cs_deploy_progress_line(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    cs_deploy_watch *w = ctx;
    cs_cli_progress *prog = &w->prog;
    cs_cli_progress_clear(prog);
    cs_deploy_start_line(w);
    /* the linkage is at the step's state (cshell/deploy.h) */
    cs_deploy_cables_row(w->lk, w->cables, step + 1);
    char cables[160] = "";
    if (w->cables->n > 0)
        snprintf(cables, sizeof cables, ", cables shortened %.4g%%, max tension %.6g N", 100 * w->cables->s[step + 1],
                 cs_deploy_cables_max(w->cables, step + 1));
    char branch[160] = "";
    if (rec->branch)
        snprintf(branch, sizeof branch, " (branch switch %s, lowest eigenvalue %.4g)", rec->branch > 0 ? "up" : "down",
                 rec->critical_eigenvalue);
    else if (!isnan(rec->other_energy))
        snprintf(branch, sizeof branch, " (the other side: %.10g J)", rec->other_energy);
    char limit[120] = "", work[80] = "interpolated between solver steps";
    if (!rec->interpolated)
        snprintf(work, sizeof work, "%d iterations in %d solver steps", rec->iterations, rec->substeps);
    if (rec->limit_point)
        snprintf(limit, sizeof limit, " (limit point: snapped through, %.6g J released)", rec->energy_released);
    else if (isfinite(rec->fold_angle))
        snprintf(limit, sizeof limit, " (fold ahead at %.4f deg: lowest eigenvalue %.4g)", rec->fold_angle / CS_DEG,
                 rec->lowest_eigenvalue);
    fprintf(stderr,
            "deploy: step %d/%d: angle %.4f deg, energy %.10g J, torque %.6g N m%s, max von Mises %.4g MPa, "
            "%s, %s%s%s%s\n",
            step + 1, nsteps, rec->alpha_bar * 180 / CS_PI, rec->energy, rec->torque, cables,
            rec->max_von_mises * 1e-6, work,
            rec->status != CS_OK ? cs_status_name(rec->status) : rec->stable ? "stable" : "not stable",
            rec->escaped ? " (escaped a saddle)" : "", branch, limit);
    if (step + 1 < nsteps) cs_cli_progress_prefix(prog, "deploy: step %d/%d", step + 2, nsteps);
    return true;
}

/* ---------------------------------------------------------------------------------- */
/* Outputs */

/* The outputs, in the order they are listed in docs/cli.md; OUTDIR holds them as one set. */
enum { CS_OUT_JSON, CS_OUT_CSV, CS_OUT_OBJ, CS_OUT_PLY, CS_OUT_DXF, CS_OUT_GLB, CS_OUT_JOINTS, CS_OUT_FLAT,
       CS_OUT_DEPLOYED, CS_OUT_CURVES, CS_OUT_COUNT };
static const char *const cs_deploy_outputs[CS_OUT_COUNT + 1] = {
    "deployed.json", "deployment.csv", "deployed.obj", "deployed.ply", "deployed.dxf", "deployed.glb", "joints.csv",
    "flat.png", "deployed.png", "deployment.png", NULL};

/* deployment.csv; with cables, their shortening, its generalized force ∂E/∂s and every cable's
 * tension (nc per row of tension) follow the columns of a deployment without. */
static cs_status cs_deploy_csv(const char *path, const cs_deploy_step *rows, int nrows, const cs_deploy_cables *c,
                               cs_error *err)
{
    const int64_t nc = c->n;
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "step,angle_deg,energy,stretch,bend,twist,torque,max_von_mises,iterations,stable,"
                     "solver_steps,limit_point,energy_released,lowest_eigenvalue,fold_angle_deg,interpolated");
    if (nc > 0) cs_atomic_printf(f, err, ",shortening,shortening_force");
    for (int64_t i = 0; i < nc; ++i) cs_atomic_printf(f, err, ",tension_%lld", (long long)i);
    cs_atomic_printf(f, err, "\n");
    for (int k = 0; k < nrows; ++k) {
        const cs_deploy_step *r = &rows[k];
        const char *yes_no = k == 0 ? "" : r->limit_point ? "true" : "false";
        char lam[32] = "", fold[32] = ""; /* empty where there is no estimate or no fold ahead */
        if (isfinite(r->lowest_eigenvalue)) snprintf(lam, sizeof lam, "%.10g", r->lowest_eigenvalue);
        if (isfinite(r->fold_angle)) snprintf(fold, sizeof fold, "%.10g", r->fold_angle * 180 / CS_PI);
        cs_atomic_printf(f, err, "%d,%.10g,%.12g,%.12g,%.12g,%.12g,%.12g,%.10g,%d,%s,%d,%s,%.12g,%s,%s,%s", k,
                         r->alpha_bar * 180 / CS_PI, r->energy, r->terms.stretch, r->terms.bend, r->terms.twist,
                         r->torque, r->max_von_mises, r->iterations, k == 0 ? "" : r->stable ? "true" : "false",
                         r->substeps, yes_no, r->energy_released, lam, fold,
                         k == 0 ? "" : r->interpolated ? "true" : "false");
        if (nc > 0) cs_atomic_printf(f, err, ",%.12g,%.12g", c->s[k], c->force[k]);
        for (int64_t i = 0; i < nc; ++i) cs_atomic_printf(f, err, ",%.12g", c->tension[k * nc + i]);
        cs_atomic_printf(f, err, "\n");
    }
    return cs_atomic_commit(&f, err);
}

/* deployment.png: energy, torque and max von Mises stress against the opening angle (the rows of
 * deployment.csv), one panel each; steps that end unstable and steps that switched branches at a
 * critical point are ringed (two points-only series per panel). Deployed by cables (nc tensions per
 * row of tension): the average angle, the energy and every cable's tension against the shortening. */
static cs_status cs_deploy_curves(const char *path, const char *name, const cs_deploy_step *rows, int nrows,
                                  bool cables, const cs_deploy_cables *cab, cs_error *err)
{
    const int64_t nc = cab->n, ncurves = cables ? nc : 0; /* the tension panel's series, one per cable */
    double *v = cs_malloc(sizeof(double) * (size_t)(6 + ncurves) * (size_t)nrows);
    if (!v) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    double *x = v, *y[3] = {v + nrows, v + 2 * nrows, v + 3 * nrows}, *unstable = v + 4 * nrows, *branch = v + 5 * nrows;
    double *ty = v + 6 * nrows;
    for (int k = 0; k < nrows; ++k) {
        const cs_deploy_step *r = &rows[k];
        x[k] = cables ? 100 * cab->s[k] : r->alpha_bar / CS_DEG;
        y[0][k] = cables ? r->alpha_bar / CS_DEG : r->energy;
        y[1][k] = cables ? r->energy : r->torque;
        y[2][k] = r->max_von_mises * 1e-6;
        unstable[k] = k > 0 && !r->stable ? 1 : NAN; /* step 0 is the start: no stability verdict */
        branch[k] = r->branch != 0 ? 1 : NAN;
        for (int64_t c = 0; c < ncurves; ++c) ty[c * nrows + k] = cab->tension[k * nc + c];
    }
    static const char *const ylabels[2][3] = {{"energy (J)", "torque (N m)", "max von Mises (MPa)"},
                                              {"average opening angle (deg)", "energy (J)", "cable tension (N)"}};
    static const double line[3] = {0.1, 0.35, 0.7}, red[3] = {0.85, 0.1, 0.1}, violet[3] = {0.55, 0.2, 0.75};
    cs_plot_series s[3][3], *ts = cs_malloc(sizeof *ts * (size_t)(ncurves > 0 ? ncurves : 1));
    char (*labels)[32] = cs_malloc(sizeof *labels * (size_t)(ncurves > 0 ? ncurves : 1));
    double *fy = cs_malloc(sizeof(double) * 6 * (size_t)nrows);
    if (!fy || !ts || !labels) {
        cs_free(v), cs_free(fy), cs_free(ts), cs_free(labels);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    cs_plot_panel panels[3];
    char title[160];
    snprintf(title, sizeof title, "deployment of %s%s", name, cables ? " by its cables" : "");
    for (int p = 0; p < 3; ++p) {
        if (p == 2 && cables) { /* the cables' tensions (automatic palette) */
            for (int64_t c = 0; c < ncurves; ++c) {
                snprintf(labels[c], sizeof labels[c], "cable %lld", (long long)c);
                ts[c] = (cs_plot_series){labels[c], nrows, x, ty + c * nrows, {-1, -1, -1}, false};
            }
            panels[p] = (cs_plot_panel){ts, (int)ncurves, cs_plot_def_default()};
        } else {
            double *fu = fy + 2 * p * nrows, *fb = fu + nrows;
            for (int k = 0; k < nrows; ++k) fu[k] = unstable[k] * y[p][k], fb[k] = branch[k] * y[p][k];
            s[p][0] = (cs_plot_series){NULL, nrows, x, y[p], {line[0], line[1], line[2]}, false};
            s[p][1] = (cs_plot_series){p == 0 ? "not stable" : NULL, nrows, x, fu, {red[0], red[1], red[2]}, true};
            s[p][2] = (cs_plot_series){p == 0 ? "branch switch" : NULL, nrows, x, fb, {violet[0], violet[1], violet[2]},
                                       true};
            panels[p] = (cs_plot_panel){s[p], 3, cs_plot_def_default()};
        }
        panels[p].def.title = p == 0 ? title : NULL;
        panels[p].def.ylabel = ylabels[cables][p];
        panels[p].def.xlabel = p < 2 ? NULL : cables ? "cable shortening (% of the rest length)" : "average opening angle (deg)";
    }
    cs_status st = cs_plot_panels_png(path, panels, 3, 900, 960, err);
    cs_free(fy), cs_free(v), cs_free(ts), cs_free(labels);
    return st;
}

/* The linkage's accepted state coloured by its vertex stresses: beams as tubes of the file's
 * section, the colour range up to the material's yield stress when it gives one. */
static cs_status cs_deploy_png(const char *path, cs_linkage *lk, const cs_linkage_file *file, const double *vm,
                               bool top, int views, const char *title, const char *subtitle, cs_error *err)
{
    cs_linkage_picture_def d = cs_linkage_picture_def_default();
    d.title = title, d.subtitle = subtitle, d.top = top, d.views = views;
    d.section = cs_linkage_file_section(file);
    double yield = cs_linkage_file_default_yield_stress(file);
    if (isfinite(yield)) d.scalar_max = yield;
    return cs_linkage_picture_png(path, lk, vm, &d, err);
}

/* Start-state record (step 0 of the table). */
static cs_status cs_deploy_start_record(cs_linkage *lk, const cs_stress_material *mat, cs_deploy_step *r,
                                        cs_deploy_cables *cables, cs_error *err)
{
    const double *q = cs_linkage_state(lk);
    *r = cs_deploy_step_none();
    r->status = CS_OK;
    r->alpha_bar = q[cs_linkage_average_angle_index(lk)];
    r->energy = cs_linkage_energy(lk, q, &r->terms);
    cs_deploy_cables_row(lk, cables, 0);
    cs_status st = cs_linkage_torque(lk, q, &r->torque, err);
    if (st == CS_OK) st = cs_linkage_von_mises(lk, q, mat, NULL, &r->max_von_mises, err);
    return st;
}

typedef struct cs_deploy_run {
    const cs_deploy_args *a;
    cs_linkage_file *file;
    cs_linkage *lk;
    cs_atomic_dir *out; /* OUTDIR, replaced as a whole at the end */
    double *vm_flat, *vm;
    cs_deploy_step *rows; /* K + 1 */
    int nrows;
    bool by_cables;       /* deployed by its cables */
    cs_deploy_cables cables;
} cs_deploy_run;

/* The design's name for titles: the file's "name", else the input's file name without its extension. */
static void cs_deploy_name(const cs_deploy_run *r, char *buf, size_t size)
{
    const char *name = cs_linkage_file_name(r->file);
    if (name && *name) {
        snprintf(buf, size, "%s", name);
        return;
    }
    const char *base = strrchr(r->a->input, '/');
    snprintf(buf, size, "%s", base ? base + 1 : r->a->input);
    char *dot = strrchr(buf, '.');
    if (dot && dot != buf) *dot = 0;
}

static cs_status cs_deploy_write(cs_deploy_run *r, const cs_linkage_deployment *dep, cs_error *err)
{
    cs_linkage *lk = r->lk;
    const double *q = cs_linkage_state(lk);
    cs_status st = cs_linkage_von_mises(lk, q, cs_linkage_file_stress(r->file), r->vm, NULL, err);
    if (st == CS_OK) st = cs_linkage_file_write(r->file, lk, dep, cs_atomic_dir_file(r->out, CS_OUT_JSON), err);
    if (st == CS_OK)
        st = cs_deploy_csv(cs_atomic_dir_file(r->out, CS_OUT_CSV), r->rows, r->nrows, &r->cables, err);
    const cs_section *sec = cs_linkage_file_section(r->file);
    if (st == CS_OK)
        st = cs_deployed_export(lk, sec, r->vm, cs_atomic_dir_file(r->out, CS_OUT_OBJ),
                                cs_atomic_dir_file(r->out, CS_OUT_DXF), cs_atomic_dir_file(r->out, CS_OUT_GLB),
                                cs_atomic_dir_file(r->out, CS_OUT_JOINTS), err);
    if (st == CS_OK) st = cs_export_linkage_mesh(cs_atomic_dir_file(r->out, CS_OUT_PLY), lk, NULL, sec, r->vm, err);
    char name[128];
    cs_deploy_name(r, name, sizeof name);
    if (st == CS_OK)
        st = cs_deploy_curves(cs_atomic_dir_file(r->out, CS_OUT_CURVES), name, r->rows, r->nrows, r->by_cables,
                              &r->cables, err);
    char sub[160];
    const cs_deploy_step *last = &r->rows[r->nrows - 1];
    int at = snprintf(sub, sizeof sub, "average opening angle %.2f deg, max von Mises %.4g MPa",
                      last->alpha_bar * 180 / CS_PI, last->max_von_mises * 1e-6);
    if (r->cables.n > 0 && at > 0 && (size_t)at < sizeof sub)
        snprintf(sub + at, sizeof sub - (size_t)at, ", max cable tension %.4g N", cs_deploy_cables_max(&r->cables, r->nrows - 1));
    char title[192];
    snprintf(title, sizeof title, "%s, deployed", name);
    if (st == CS_OK)
        st = cs_deploy_png(cs_atomic_dir_file(r->out, CS_OUT_DEPLOYED), lk, r->file, r->vm, false, r->a->views, title,
                           sub, err);
    if (st == CS_OK) st = cs_atomic_dir_commit(&r->out, err);
    if (st == CS_OK) cs_cli_utilization_warnings("deploy", r->a->input, lk, r->file, r->vm);
    return st;
}

/* flat.png: the flat layout from above. Without a saved state it is the start state; a file that
 * continues from a saved state gets its layout built afresh from its definition (the joints'
 * flat positions), not the saved 3D state. */
static cs_status cs_deploy_flat_png(cs_deploy_run *r, const cs_stress_material *mat, cs_error *err)
{
    bool saved = cs_linkage_file_has_state(r->file);
    cs_linkage *flat = saved ? cs_linkage_create(cs_linkage_file_def(r->file), err) : r->lk;
    double *vm = saved && flat ? cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(flat)) : r->vm_flat;
    cs_status st = !flat ? err->status : !vm ? cs_error_set(err, CS_ERR_NOMEM, "out of memory") : CS_OK;
    double vmax = 0;
    if (st == CS_OK) st = cs_linkage_von_mises(flat, cs_linkage_state(flat), mat, vm, &vmax, err);
    char sub[160], name[128], title[192];
    if (st == CS_OK) {
        snprintf(sub, sizeof sub, "average opening angle %.2f deg, max von Mises %.4g MPa",
                 cs_linkage_state(flat)[cs_linkage_average_angle_index(flat)] * 180 / CS_PI, vmax * 1e-6);
        cs_deploy_name(r, name, sizeof name);
        snprintf(title, sizeof title, saved ? "%s, flat layout (from above)" : "%s, start state (from above)", name);
        st = cs_deploy_png(cs_atomic_dir_file(r->out, CS_OUT_FLAT), flat, r->file, vm, true, 1, title, sub, err);
    }
    if (saved) cs_free(vm), cs_linkage_destroy(&flat);
    return st;
}

static int cs_deploy_go(cs_deploy_run *r, cs_error *err)
{
    const cs_deploy_args *a = r->a;
    cs_linkage_deployment dep = cs_linkage_file_deployment(r->file);
    if (!isnan(a->angle)) dep.angle = a->angle * CS_PI / 180, dep.delta = NAN;
    if (!isnan(a->delta)) dep.delta = a->delta * CS_PI / 180, dep.angle = NAN;
    if (a->steps > 0) dep.steps = a->steps;
    dep.perturbation = cs_linkage_file_perturbation(r->file, a->direction);
    /* by the cables: --shorten, else the file's shortening when no angle is asked for */
    double shorten = a->shorten;
    if (isnan(shorten) && isnan(a->angle) && isnan(a->delta) && cs_linkage_file_shortening(r->file) > 0)
        shorten = cs_linkage_file_shortening(r->file);
    const bool cables = r->by_cables = !isnan(shorten);
    r->cables.n = cs_linkage_ncables(r->lk);
    if (cables && r->cables.n == 0) {
        cs_cli_error("deploy: option '--shorten': %s has no cables (give them with --cables FILE.json)", a->input);
        return CS_EXIT_INPUT;
    }
    if (cables) dep.angle = NAN, dep.delta = 0; /* not used; the average angle is free */
    if (isnan(dep.angle) && isnan(dep.delta))
        return cs_cli_usage_error("deploy", "missing the target: '--angle DEG' or '--delta DEG' (the file has no "
                                            "deployment angle)");
    double start = cs_linkage_state(r->lk)[cs_linkage_average_angle_index(r->lk)];
    double target = isnan(dep.angle) ? start + dep.delta : dep.angle;
    if (!cables && !(target > 0 && target < CS_PI)) {
        if (!isnan(a->delta))
            cs_cli_error("deploy: option '--delta': %g degrees from %.4g takes the average angle to %.4g, outside (0, "
                         "180) degrees", a->delta, start * 180 / CS_PI, target * 180 / CS_PI);
        else
            cs_cli_error("%s: deployment.delta_deg: the average angle would reach %.4g degrees, outside (0, 180)",
                         a->input, target * 180 / CS_PI);
        return CS_EXIT_INPUT;
    }
    int K = dep.steps;
    int64_t nvm = cs_linkage_von_mises_count(r->lk);
    r->rows = cs_calloc((size_t)K + 1, sizeof *r->rows);
    r->vm_flat = cs_malloc(sizeof(double) * (size_t)nvm);
    r->vm = cs_malloc(sizeof(double) * (size_t)nvm);
    size_t nc = (size_t)(r->cables.n > 0 ? r->cables.n : 1);
    r->cables.s = cs_calloc((size_t)K + 1, sizeof(double));
    r->cables.force = cs_calloc((size_t)K + 1, sizeof(double));
    r->cables.tension = cs_calloc(((size_t)K + 1) * nc, sizeof(double));
    if (!r->rows || !r->vm_flat || !r->vm || !r->cables.s || !r->cables.force || !r->cables.tension) {
        cs_cli_error("out of memory");
        return CS_EXIT_INTERNAL;
    }
    const cs_stress_material *mat = cs_linkage_file_stress(r->file);
    cs_status st = cs_deploy_start_record(r->lk, mat, &r->rows[0], &r->cables, err);
    if (st == CS_OK)
        st = cs_linkage_von_mises(r->lk, cs_linkage_state(r->lk), mat, r->vm_flat, NULL, err);
    if (st != CS_OK) {
        cs_cli_error("%s: %s", a->input, err->message);
        return cs_cli_exit_code(st);
    }
    st = cs_deploy_flat_png(r, mat, err);
    if (st != CS_OK) {
        cs_cli_error("%s", err->message);
        return cs_cli_exit_code(st);
    }
    cs_deploy_def def = cs_deploy_def_default();
    def.target_angle = target;
    def.steps = K;
    if (cables) {
        /* the cables' tension opens the linkage: its average angle is a result */
        st = cs_linkage_set_fixed(r->lk, cs_linkage_average_angle_index(r->lk), false, err);
        if (st != CS_OK) {
            cs_cli_error("%s: %s", a->input, err->message);
            return cs_cli_exit_code(st);
        }
    }
    def.perturbation = dep.perturbation;
    def.branching = a->branching == 1 ? CS_DEPLOY_BRANCH_BUMP : CS_DEPLOY_BRANCH_EIGEN;
    if (a->stepping >= 0) def.stepping = a->stepping == 1 ? CS_DEPLOY_STEP_FIXED : CS_DEPLOY_STEP_ADAPTIVE;
    if (a->outputs >= 0) def.outputs = a->outputs == 1 ? CS_DEPLOY_OUTPUT_EXACT : CS_DEPLOY_OUTPUT_INTERPOLATED;
    def.materials = mat;
    cs_deploy_watch watch = {.lk = r->lk, .cables = &r->cables};
    if (cables)
        snprintf(watch.start_at, sizeof watch.start_at, "shortening %.6g", cs_linkage_cable_shortening(r->lk));
    else
        snprintf(watch.start_at, sizeof watch.start_at, "angle %.6g deg",
                 cs_linkage_state(r->lk)[cs_linkage_average_angle_index(r->lk)] / CS_DEG);
    def.start_report = &watch.start;
    cs_cli_progress *prog = &watch.prog;
    cs_cli_progress_init(prog);
    cs_cli_progress_prefix(prog, "deploy: step 1/%d", K);
    def.progress = cs_deploy_progress_line, def.progress_ctx = &watch;
    def.newton.verbose = a->verbose;
    def.newton.iteration = cs_cli_progress_newton, def.newton.iteration_ctx = prog;
    int64_t n = cs_linkage_nvars(r->lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    if (!q) {
        cs_cli_error("out of memory");
        return CS_EXIT_INTERNAL;
    }
    memcpy(q, cs_linkage_state(r->lk), sizeof(double) * (size_t)n);
    cs_status dst = cables ? cs_linkage_deploy_cables(r->lk, q, shorten, &def, r->rows + 1, err)
                           : cs_linkage_deploy(r->lk, q, &def, r->rows + 1, err);
    cs_cli_progress_clear(prog);
    cs_deploy_start_line(&watch); /* when no step's line came (the first step failed) */
    cs_free(q);
    if (dst < 0) {
        cs_cli_error("%s: deploy: %s", a->input, err->message);
        return cs_cli_exit_code(dst);
    }
    char msg[CS_ERROR_MSG_LEN];
    snprintf(msg, sizeof msg, "%s", err->message);
    r->nrows = 1;
    while (r->nrows <= K && r->rows[r->nrows].status == CS_OK) ++r->nrows;
    cs_linkage_deployment saved = {NAN, NAN, K, dep.perturbation};
    cs_error_clear(err);
    st = cs_deploy_write(r, &saved, err);
    if (st != CS_OK) {
        cs_cli_error("%s", err->message);
        return cs_cli_exit_code(st);
    }
    if (dst == CS_NOT_POSDEF) {
        cs_cli_error("warning: %s: the final state is not stable (a saddle: try --up or --down); outputs written to %s",
                     a->input, a->outdir);
        return CS_EXIT_UNSTABLE;
    }
    if (dst != CS_OK) {
        cs_cli_error("warning: %s: step %d did not converge (%s: %s); outputs written to %s for the last converged "
                     "state (try more --steps, the other side with --up or --down, or --branching bump)", a->input,
                     r->nrows, cs_status_name(dst), msg, a->outdir);
        return CS_EXIT_NOT_CONVERGED;
    }
    return CS_EXIT_OK;
}

/* The command line's model choices over the file's. */
static int cs_deploy_model(cs_linkage_file *f, const cs_deploy_args *a)
{
    cs_linkage_model_def m = cs_linkage_file_model(f);
    if (a->rest < 0 && a->stacking < 0 && !a->no_rest_solve) return CS_EXIT_OK;
    if (a->rest >= 0) m.rest = a->rest == 0 ? CS_LINKAGE_REST_FLAT : CS_LINKAGE_REST_STRAIGHT;
    if (a->stacking >= 0) m.stacking = a->stacking == 0 ? CS_LINKAGE_STACK_SECTIONS : CS_LINKAGE_STACK_NONE;
    if (a->no_rest_solve) m.rest_length_solve = false;
    cs_error err;
    if (cs_linkage_file_set_model(f, &m, &err) != CS_OK) {
        cs_cli_error("%s: %s", a->input, err.message);
        return cs_cli_exit_code(err.status);
    }
    return CS_EXIT_OK;
}

/* The linkage, with a line on its rest-length solve when one ran. */
static cs_linkage *cs_deploy_create(const cs_linkage_file *f, const cs_deploy_args *a, cs_error *err)
{
    cs_rest_length_report rep;
    cs_linkage *lk = cs_linkage_file_create_report(f, &rep, err);
    if (lk && cs_linkage_set_threads(lk, a->threads, err) != CS_OK) cs_linkage_destroy(&lk);
    if (lk && rep.iterations + rep.newton_iterations > 0)
        fprintf(stderr, "deploy: %s: rest lengths of the assembled state: energy %.6g -> %.6g J, %d iterations "
                "(%d Newton), %.2f s\n", a->input, rep.energy0, rep.energy, rep.iterations, rep.newton_iterations,
                rep.seconds);
    return lk;
}

/* The cables of a cshell.cables/1 file on lk, replacing the linkage file's. */
static int cs_deploy_cables_file(cs_linkage *lk, const char *path)
{
    cs_error err;
    cs_cables_file *cf = cs_cables_file_load(path, &err);
    cs_status st = cf ? cs_cables_file_apply(cf, lk, &err) : err.status;
    cs_cables_file_destroy(&cf);
    if (st != CS_OK) cs_cli_error("%s", err.message);
    return st == CS_OK ? CS_EXIT_OK : cs_cli_exit_code(st);
}

static int cs_deploy_main(const cs_deploy_args *a)
{
    cs_error err;
    cs_error_clear(&err);
    cs_deploy_run r;
    memset(&r, 0, sizeof r);
    r.a = a;
    r.file = cs_cli_ends_with(a->input, ".obj") ? cs_linkage_file_from_obj(a->input, a->section, &err)
                                        : cs_design_or_linkage_load(a->input, &err);
    int code = CS_EXIT_OK;
    if (!r.file) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    code = cs_deploy_model(r.file, a);
    if (code == CS_EXIT_OK && !(r.lk = cs_deploy_create(r.file, a, &err))) {
        cs_cli_error("%s: %s", a->input, err.message);
        code = cs_cli_exit_code(err.status);
    }
    if (code == CS_EXIT_OK && a->cables) code = cs_deploy_cables_file(r.lk, a->cables);
    if (code == CS_EXIT_OK && !(r.out = cs_atomic_dir_open(a->outdir, cs_deploy_outputs, &err))) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(err.status);
    }
    if (code == CS_EXIT_OK) code = cs_deploy_go(&r, &err);
    cs_atomic_dir_abort(&r.out); /* after a failure: OUTDIR stays as it was */
    cs_linkage_destroy(&r.lk);
    cs_linkage_file_destroy(&r.file);
    cs_free(r.rows), cs_free(r.vm), cs_free(r.vm_flat);
    cs_free(r.cables.s), cs_free(r.cables.force), cs_free(r.cables.tension);
    return code;
}

int cs_cmd_deploy(int argc, char **argv)
{
    cs_deploy_args a;
    memset(&a, 0, sizeof a);
    a.angle = a.delta = a.shorten = NAN;
    a.rest = a.stacking = a.stepping = a.outputs = -1;
    a.views = 1;
    a.threads = 1;
    int code = cs_deploy_parse(argc, argv, &a);
    if (code == -1) return CS_EXIT_OK;
    if (code != CS_EXIT_OK) return code;
    return cs_deploy_main(&a);
}
