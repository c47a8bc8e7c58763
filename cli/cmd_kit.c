/* `cshell kit`: a kit of parts for a set of designs (thesis chapter 5; docs/kit.md, docs/cli.md):
 * every design rationalized into straight elements at rigid corners, the elements of all designs
 * projected together onto linear, end and angular parts (eq. 5.5–5.9), optionally the two stages of
 * §5.7 (stage 1 over the elements with the projection energy, stage 2 over the parts at a fixed
 * assignment), each design rebuilt from its parts, its assembly equilibrium solved and deployed next
 * to the curved original; kit.json, one picture per design coloured by linear part, and with the
 * stages report.json and history.csv. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cshell/align.h"
#include "cshell/kit_format.h"
#include "commands.h"
#include "kit_common.h"
#include "kit_fab.h"
#include "kit_ortho.h"
#include "kit_mpi.h"
#include "kit_stages.h"
#include "kit_sweep.h"

static const char cs_kit_help[] =
    "usage: cshell kit DESIGN.json... [options] -o OUTDIR\n"
    "       cshell kit --project DESIGN.json --kit KIT.json [options] -o OUTDIR\n\n"
    "Rationalize designs into a shared kit of parts: every curved beam becomes straight beams\n"
    "joined at rigid corners (one corner between neighbouring joints, on the curve's tangent lines\n"
    "at both joints), and the elements of all designs are grouped into a few parts by the\n"
    "projection of thesis eq. 5.5-5.9 (k-means with mirrored parts). With --stage1-iterations the\n"
    "elements are first optimized (thesis eq. 5.12) for the design preservation energy F (rest and\n"
    "deployed energies over the start's deployed energy, plus the fit of the deployed joints to the\n"
    "curved design's) plus the projection energy, the assignment re-computed between iterations;\n"
    "with --stage2-iterations the parts are then optimized for F at that assignment (eq. 5.13).\n"
    "Each design is then rebuilt from its parts, assembled (its rest equilibrium, pre-stressed where\n"
    "parts differ from the elements) and deployed as its file says, beside the curved design.\n"
    "The inputs may instead be orthogonal gridshells (cshell.ortho/1: a surface, its isolines, the\n"
    "lamellas; all inputs of one kit of the same kind): each grid is laid out and solved near its\n"
    "surface, its F its energy over the start's plus the fit of its joints to the surface, the same\n"
    "stages optional, and rebuilt from the parts and solved again (--sweep, and --project onto a\n"
    "kit of grids, as for C-shells).\n"
    "With --project a new design is built from an existing kit (thesis 5.8): the kit's parts stay\n"
    "as they are, the design's elements are optimized for F plus the projection energy onto them\n"
    "(--stage1-iterations, default 20 here), then every element is replaced by its nearest part.\n\n"
    "options:\n"
    "      --linear-parts M      parts of two lengths (corner-joint, joint-corner), default 8\n"
    "      --end-parts E         parts of one length (rods ending at a joint), default 2\n"
    "      --angular-parts K     corner angles, default 5\n"
    "      --seed S              of the k-means++ initialization, default 1\n"
    "      --corner-stiffness F  bending and twisting stiffness factor of the corner edges, >= 1,\n"
    "                            default 1000\n"
    "      --stage1-iterations N optimizer iterations over the elements, default 0 (none: the\n"
    "                            direct projection)\n"
    "      --stage2-iterations N optimizer iterations over the parts, default 0\n"
    "      --target-weight W     w_T of the fit in F, >= 0, default 10000\n"
    "      --projection-weight W w_c of the projection energy (stage 1), > 0 (>= 0 with --project),\n"
    "                            default 1000\n"
    "      --projection-rounds R stage 1 as R rounds (iterations shared equally), w_c multiplied by\n"
    "                            --projection-growth after each (docs/kit.md \"Stage 1\"), default one\n"
    "                            per 50 iterations, 1 to 4 (1 with --project)\n"
    "      --projection-growth G the factor of w_c from one round to the next, >= 1, default 10\n"
    "      --snap-steps S        the designs move to a new point of the stages (a round's start,\n"
    "                            the snap onto the parts) in at least S equal steps, >= 1, default 8\n"
    "      --threads N           designs evaluated at once in the stages, >= 1, default the\n"
    "                            number of cores (per process under mpirun: one process per\n"
    "                            group of designs, docs/kit.md \"Running on a cluster\")\n"
    "      --project DESIGN.json the design to build from the kit of --kit (no other designs, part\n"
    "                            counts, seed or stage 2: the parts are the kit's)\n"
    "      --kit KIT.json        the kit (cshell.kit/1, as this command writes it) for --project\n"
    "      --pieces all|reuse    pieces to cut: one per use over all designs (all, default), or per\n"
    "                            part the most one design uses (reuse: designs built in turn)\n"
    "      --sheet WxH           bed size in mm for the cut pieces (e.g. 600x400): as many sheets\n"
    "                            as needed, each of one sheet thickness (the thinnest first)\n"
    "      --sheet-width MM      bed width with an unbounded height (one sheet per thickness),\n"
    "                            default 600\n"
    "      --gap MM              spacing between pieces and margin along the sheet edges, default 5\n"
    "      --packing KIND        shapes (nest the outlines, default) or boxes (their rectangles)\n"
    "      --hole-diameter MM    joint hole diameter, default 3 (0: no holes)\n"
    "      --sweep M1,M2,...     one kit per count of linear parts (instead of --linear-parts),\n"
    "                            each into DIR/partsM/, with DIR/sweep.csv (one row per count)\n"
    "                            and DIR/sweep.png (thesis Fig. 5.14; docs/kit.md)\n"
    "      --resume              with --sweep: keep the counts DIR/sweep.csv already has\n"
    "      --verbose             also one line per process: the designs it set up and rebuilt (under\n"
    "                            mpirun each process its own block) and its equilibrium solves\n"
    "  -o, --output DIR          output directory (created; replaced as a whole, with --sweep\n"
    "                            kept and its partsM/ replaced)\n"
    "  -h, --help                show this help\n\n"
    "outputs in DIR: kit.json (parts in m and degrees with their use counts, and per design its\n"
    "elements' parts, the assembly and deployed energies and the deployed joints' distance to the\n"
    "curved design), designK.png (design K deployed from its parts, beams coloured by linear part),\n"
    "the cut pieces of the linear and end parts parts_sheet_K.svg and .dxf (as cshell layout cuts\n"
    "them: mm, layers cut, engrave, score; each states its sheet thickness), parts.csv (every part,\n"
    "its dimensions, sheet thickness, uses per design and pieces to make) and assembly_designK.csv\n"
    "(per element of design K: rod, part, mirrored, joint ID, piece, the corners' angular parts and\n"
    "angles);\n"
    "with a stage also report.json (per design F, its terms, energies and deviation at the start,\n"
    "after stage 1 and from the kit) and history.csv (one row per iteration); with --project always,\n"
    "kit.json then holds the kit's parts with this design's uses. One progress line per\n"
    "iteration, one summary line per design, one for the cut pieces and one for the kit go to\n"
    "stderr.\n\n"
    "exit codes: 0 success, 1 a deployed state is not stable, 2 usage error, 3 invalid design or kit\n"
    "(also a hole not narrower than the beams, a piece that fits the sheet in no orientation), 4 file\n"
    "not readable or writable, 5 an equilibrium did not converge, 6 internal error.\n";

enum { K_OUTPUT, K_LINEAR, K_END, K_ANGULAR, K_SEED, K_STIFF, K_STAGE1, K_STAGE2, K_WTARGET, K_WPROJ, K_ROUNDS, K_GROWTH, K_SNAP, K_THREADS, K_PROJECT,
       K_KIT, K_PIECES, K_SHEET, K_SHEET_W, K_GAP, K_PACKING, K_HOLE, K_SWEEP, K_RESUME, K_VERBOSE, K_HELP, K_COUNT };

static const cs_cli_option cs_kit_options[] = {
    [K_OUTPUT] = {"output", 'o', true},        [K_LINEAR] = {"linear-parts", 0, true},
    [K_END] = {"end-parts", 0, true},          [K_ANGULAR] = {"angular-parts", 0, true},
    [K_SEED] = {"seed", 0, true},              [K_STIFF] = {"corner-stiffness", 0, true},
    [K_STAGE1] = {"stage1-iterations", 0, true}, [K_STAGE2] = {"stage2-iterations", 0, true},
    [K_WTARGET] = {"target-weight", 0, true},  [K_WPROJ] = {"projection-weight", 0, true},
    [K_ROUNDS] = {"projection-rounds", 0, true}, [K_GROWTH] = {"projection-growth", 0, true},
    [K_SNAP] = {"snap-steps", 0, true},
    [K_THREADS] = {"threads", 0, true},        [K_PROJECT] = {"project", 0, true},
    [K_KIT] = {"kit", 0, true},                [K_PIECES] = {"pieces", 0, true},
    [K_SHEET] = {"sheet", 0, true},            [K_SHEET_W] = {"sheet-width", 0, true},
    [K_GAP] = {"gap", 0, true},                [K_PACKING] = {"packing", 0, true},
    [K_HOLE] = {"hole-diameter", 0, true},     [K_SWEEP] = {"sweep", 0, true},
    [K_RESUME] = {"resume", 0, false},         [K_VERBOSE] = {"verbose", 0, false},
    [K_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

enum { KIT_MAX_DESIGNS = CS_CLI_KIT_MAX_DESIGNS };

typedef struct kit_args {
    const char *inputs[KIT_MAX_DESIGNS];
    int ninputs;
    const char *output;
    int parts[CS_KIT_NKINDS];
    int seed;
    double stiffness;
    int iterations[2]; /* of stage 1 and 2 */
    double w_target, w_projection;
    int weight_rounds;    /* stage 1's rounds in w_c (cs_kit_opt_def) */
    double weight_growth; /* w_c's factor between them */
    int snap_steps;       /* the least steps of a move to a new q̃ (cs_kit_opt_def) */
    int threads; /* 0: the default */
    const char *kit;   /* --kit: project the design onto this kit (thesis §5.8) */
    cs_cli_kit_fab_args fab; /* the cut pieces */
    const char *sweep; /* --sweep: the counts of linear parts (kit_sweep.h) */
    bool verbose;      /* a line per process: the designs it set up and its solves */
    bool given[K_COUNT];
} kit_args;

/* --project's checks after parsing: one design, the parts, seed and no stage 2 from the kit, the
 * default stage 1 (20 iterations); without it --kit is refused and w_c must be > 0. */
static int check_project(kit_args *a, const char *project)
{
    /* by default a round per 50 iterations, at most 4 (a round needs iterations to settle at its w_c);
     * one with --project, whose w_c is the user's trade-off (thesis Fig. 5.13) */
    int per50 = a->iterations[0] / 50;
    if (!a->given[K_ROUNDS]) a->weight_rounds = project || per50 < 1 ? 1 : per50 > 4 ? 4 : per50;
    if (!project) {
        if (a->kit) return cs_cli_usage_error("kit", "--kit needs --project DESIGN.json");
        if (!(a->w_projection > 0)) return cs_cli_usage_error("kit", "--projection-weight must be > 0");
        return CS_EXIT_OK;
    }
    if (!a->kit) return cs_cli_usage_error("kit", "--project needs --kit KIT.json");
    if (a->ninputs > 0) return cs_cli_usage_error("kit", "--project takes one design (no DESIGN.json... besides)");
    static const int fixed[] = {K_LINEAR, K_END, K_ANGULAR, K_SEED, K_STAGE2};
    for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; ++i)
        if (a->given[fixed[i]])
            return cs_cli_usage_error("kit", "--%s does not apply with --project (the parts are the kit's)",
                                      cs_kit_options[fixed[i]].name);
    a->inputs[a->ninputs++] = project;
    if (!a->given[K_STAGE1]) a->iterations[0] = 20;
    return CS_EXIT_OK;
}

static int parse(int argc, char **argv, kit_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "kit", argc, argv);
    const char *v = NULL, *project = NULL;
    int k;
    bool ok = true;
    while (ok && (k = cs_cli_next(&it, cs_kit_options, &v)) != CS_CLI_END) {
        if (k >= 0 && k < K_COUNT) a->given[k] = true;
        switch (k) {
        case CS_CLI_BAD: return CS_EXIT_USAGE;
        case K_HELP: fputs(cs_kit_help, stdout); return -1;
        case CS_CLI_POSITIONAL:
            if (a->ninputs == KIT_MAX_DESIGNS) return cs_cli_usage_error("kit", "at most %d designs", KIT_MAX_DESIGNS);
            a->inputs[a->ninputs++] = v;
            break;
        case K_OUTPUT: a->output = v; break;
        case K_LINEAR: ok = cs_cli_int("kit", "linear-parts", v, 1, 100000, &a->parts[CS_KIT_LINEAR]); break;
        case K_END: ok = cs_cli_int("kit", "end-parts", v, 1, 100000, &a->parts[CS_KIT_END]); break;
        case K_ANGULAR: ok = cs_cli_int("kit", "angular-parts", v, 1, 100000, &a->parts[CS_KIT_ANGULAR]); break;
        case K_SEED: ok = cs_cli_int("kit", "seed", v, 0, 2147483647, &a->seed); break;
        case K_STIFF: ok = cs_cli_number("kit", "corner-stiffness", v, 1, 1e12, false, &a->stiffness); break;
        case K_STAGE1: ok = cs_cli_int("kit", "stage1-iterations", v, 0, 1000000, &a->iterations[0]); break;
        case K_STAGE2: ok = cs_cli_int("kit", "stage2-iterations", v, 0, 1000000, &a->iterations[1]); break;
        case K_WTARGET: ok = cs_cli_number("kit", "target-weight", v, 0, 1e300, false, &a->w_target); break;
        case K_WPROJ: ok = cs_cli_number("kit", "projection-weight", v, 0, 1e300, false, &a->w_projection); break;
        case K_ROUNDS: ok = cs_cli_int("kit", "projection-rounds", v, 1, 100, &a->weight_rounds); break;
        case K_GROWTH: ok = cs_cli_number("kit", "projection-growth", v, 1, 1e6, false, &a->weight_growth); break;
        case K_SNAP: ok = cs_cli_int("kit", "snap-steps", v, 1, 1000, &a->snap_steps); break;
        case K_THREADS: ok = cs_cli_int("kit", "threads", v, 1, 256, &a->threads); break;
        case K_PROJECT: project = v; break;
        case K_KIT: a->kit = v; break;
        case K_PIECES: case K_SHEET: case K_SHEET_W: case K_GAP: case K_PACKING: case K_HOLE:
            ok = cs_cli_kit_fab_option(&a->fab, cs_kit_options[k].name, v);
            break;
        case K_SWEEP: a->sweep = v; break;
        case K_VERBOSE: a->verbose = true; break;
        }
    }
    if (!ok) return CS_EXIT_USAGE;
    int code = check_project(a, project);
    if (code == CS_EXIT_OK) code = cs_cli_kit_sweep_check(a->sweep, a->given[K_RESUME], a->given[K_LINEAR], project != NULL);
    if (code != CS_EXIT_OK) return code;
    if (a->ninputs == 0) return cs_cli_usage_error("kit", "missing the designs (DESIGN.json...)");
    if (!a->output) return cs_cli_usage_error("kit", "missing the output directory (-o OUTDIR)");
    cs_cli_file files[KIT_MAX_DESIGNS + 2];
    int nf = 0;
    for (int i = 0; i < a->ninputs; ++i) files[nf++] = (cs_cli_file){a->inputs[i], "design", false};
    if (a->kit) files[nf++] = (cs_cli_file){a->kit, "--kit", false};
    files[nf++] = (cs_cli_file){a->output, "-o", true};
    return cs_cli_distinct("kit", nf, files) ? CS_EXIT_OK : CS_EXIT_USAGE;
}

/* One design of the kit. */
typedef struct kit_design {
    cs_design_file *df;
    cs_linkage_file *lf;
    cs_kit_rational *r;
    cs_linkage *curved;
    int64_t var0, el0;            /* its first entry of the joint q̃ and of the joint elements */
    double rest_energy, energy;   /* assembly and deployed energies (J) */
    double deviation;             /* rms deployed joint distance to the curved design / its diagonal */
    cs_status deploy_status;
    cs_kit_preserve *pv;          /* with a stage: its preservation energy (on the process that sets it up) */
    int64_t setup_solves;         /* the equilibrium solves of pv's set-up */
    double seconds[2];            /* wall time of its set-up and of its rebuild here (--verbose) */
    cs_linkage_snapshot *snap;    /* its state from the parts, shared with rank 0 */
} kit_design;

typedef struct kit_run {
    const kit_args *a;
    const cs_cli_procs *procs; /* under mpirun: this process (rank 0 writes and reports) */
    int first, end;            /* the designs this process sets up, evaluates and rebuilds */
    kit_design d[KIT_MAX_DESIGNS];
    int64_t nv, nel;
    double *qt, *qk;
    cs_kit_element *el;
    cs_kit_projection *pr;
    double P;
    cs_kit_file *kit; /* --project: the kit whose parts are fixed */
    kit_design *keep; /* --sweep: the designs' files and curved deployments kept across the counts
                         (their df, lf and curved; NULL for one kit) */
    /* the stages */
    bool optimize;
    cs_cli_kit_stages s;
} kit_run;

static cs_status load_designs(kit_run *k, cs_error *err)
{
    cs_kit_rational_def rd = cs_kit_rational_def_default();
    rd.corner_stiffness = k->a->stiffness;
    for (int i = 0; i < k->a->ninputs; ++i) {
        kit_design *d = &k->d[i];
        if (k->keep && k->keep[i].lf) d->df = k->keep[i].df, d->lf = k->keep[i].lf, d->curved = k->keep[i].curved;
        if (!d->df && !(d->df = cs_design_file_load(k->a->inputs[i], err))) return err->status;
        if (!d->lf && !(d->lf = cs_design_file_linkage(d->df, err))) return err->status;
        d->r = cs_kit_rational_create(cs_linkage_file_def(d->lf), &rd, err);
        if (!d->r) {
            char msg[sizeof err->message];
            snprintf(msg, sizeof msg, "%s", err->message);
            return cs_error_set(err, err->status, "%s: %s", k->a->inputs[i], msg);
        }
        d->var0 = k->nv, d->el0 = k->nel;
        k->nv += cs_kit_rational_nvars(d->r), k->nel += cs_kit_rational_nelements(d->r);
    }
    k->qt = cs_malloc(sizeof(double) * (size_t)(k->nv + 1));
    k->qk = cs_malloc(sizeof(double) * (size_t)(k->nv + 1));
    k->el = cs_malloc(sizeof *k->el * (size_t)(k->nel + 1));
    if (!k->qt || !k->qk || !k->el) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_kit_rational *r[KIT_MAX_DESIGNS];
    int64_t var0[KIT_MAX_DESIGNS], el0[KIT_MAX_DESIGNS];
    for (int i = 0; i < k->a->ninputs; ++i) r[i] = k->d[i].r, var0[i] = k->d[i].var0, el0[i] = k->d[i].el0;
    cs_cli_kit_concat(k->a->ninputs, r, var0, el0, k->qt, k->el);
    return CS_OK;
}

/* The deployment the design file asks of lk from its state (its angle or delta, steps and side). */
static cs_deploy_def file_deployment(const kit_design *d, cs_linkage *lk)
{
    cs_linkage_deployment dep = cs_linkage_file_deployment(d->lf);
    cs_deploy_def dd = cs_deploy_def_default();
    double start = cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)];
    dd.target_angle = isnan(dep.angle) ? start + (isnan(dep.delta) ? 0 : dep.delta) : dep.angle;
    dd.steps = dep.steps, dd.perturbation = cs_linkage_file_perturbation(d->lf, 0);
    return dd;
}

/* Deploy lk as the design file says. */
static cs_status deploy_like_file(const kit_design *d, cs_linkage *lk, cs_error *err)
{
    cs_deploy_def dd = file_deployment(d, lk);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    if (!q) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_status st = cs_linkage_deploy(lk, q, &dd, NULL, err);
    cs_free(q);
    return st;
}

/* Joint positions of lk's accepted state (3 per joint) into p. */
static void joint_positions(const cs_linkage *lk, double *p)
{
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        memcpy(p + 3 * j, cs_linkage_state(lk) + cs_linkage_joint_var(lk, j), 3 * sizeof(double));
}

static cs_status joint_deviation(const cs_linkage *a, const cs_linkage *b, double *dev, cs_error *err)
{
    int64_t nj = cs_linkage_njoints(a);
    double *p = cs_malloc(sizeof(double) * 6 * (size_t)(nj > 0 ? nj : 1));
    if (!p) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    joint_positions(a, p);
    joint_positions(b, p + 3 * nj);
    *dev = cs_relative_rms(p, p + 3 * nj, nj);
    cs_free(p);
    return CS_OK;
}

/* The curved original deployed as its file says. */
static cs_status deploy_curved(kit_design *d, cs_error *err)
{
    d->curved = cs_linkage_file_create(d->lf, err);
    if (!d->curved) return err->status;
    cs_status st = deploy_like_file(d, d->curved, err);
    return st < CS_OK ? st : CS_OK;
}

/* Rebuild design i from its parts, assemble and deploy it beside its curved original (k: the run;
 * the designs on the threads at once). */
static cs_status realize(void *ctx, int i, cs_error *err)
{
    kit_run *k = ctx;
    kit_design *d = &k->d[i];
    cs_linkage *lk = cs_kit_rational_linkage(d->r);
    cs_status st = cs_kit_rational_set(d->r, k->qk + d->var0, err);
    cs_newton_report rep;
    if (st == CS_OK) st = cs_kit_rational_rest_solve(d->r, &rep, err);
    if (st < CS_OK) return st;
    d->rest_energy = rep.energy;
    cs_status rest = st;
    if (!d->curved && (st = deploy_curved(d, err)) < CS_OK) return st;
    d->deploy_status = deploy_like_file(d, lk, err);
    if (d->deploy_status < CS_OK) return d->deploy_status;
    d->energy = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    if (d->deploy_status == CS_OK && rest != CS_OK) d->deploy_status = rest;
    return joint_deviation(d->curved, lk, &d->deviation, err);
}

/* The numbers of a rebuilt design shared between processes: its energies, deviation and deploy
 * status, then its linkage's snapshot (its state with the frames it was reached by: rank 0 draws
 * every design as the process that rebuilt it left it). */
enum { R_REST, R_ENERGY, R_DEVIATION, R_STATUS, R_STATE };

static cs_status realize_design(void *ctx, int i, double *v, cs_error *err)
{
    kit_run *k = ctx;
    kit_design *d = &k->d[i];
    double t0 = cs_clock_seconds();
    cs_status st = realize(ctx, i, err);
    d->seconds[1] = cs_clock_seconds() - t0;
    if (st != CS_OK) return st;
    v[R_REST] = d->rest_energy, v[R_ENERGY] = d->energy, v[R_DEVIATION] = d->deviation;
    v[R_STATUS] = d->deploy_status;
    int64_t n;
    cs_linkage_snapshot_save(d->snap, cs_kit_rational_linkage(d->r));
    const double *data = cs_linkage_snapshot_data(d->snap, &n);
    memcpy(v + R_STATE, data, sizeof(double) * (size_t)n);
    return CS_OK;
}

/* Every design rebuilt by the process that set it up, its results on every process and, on rank 0
 * (which draws them), its linkage at its deployed state from the parts. */
static cs_status realize_all(kit_run *k, cs_error *err)
{
    int nd = k->a->ninputs;
    int64_t size[KIT_MAX_DESIGNS];
    cs_status st = CS_OK;
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        kit_design *d = &k->d[i];
        if (!(d->snap = cs_linkage_snapshot_create(cs_kit_rational_linkage(d->r), err))) st = err->status;
        else cs_linkage_snapshot_data(d->snap, &size[i]), size[i] += R_STATE;
    }
    cs_cli_shared sh = {0};
    if (st == CS_OK) st = cs_cli_mpi_designs(k->procs, k->a->threads, nd, size, realize_design, k, &sh, err);
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        if (i >= k->first && i < k->end) continue;
        kit_design *d = &k->d[i];
        const double *v = cs_cli_mpi_values(&sh, i);
        d->rest_energy = v[R_REST], d->energy = v[R_ENERGY], d->deviation = v[R_DEVIATION];
        d->deploy_status = (cs_status)(int)v[R_STATUS];
        if (k->procs->rank == 0)
            st = cs_cli_mpi_take_state(d->r, k->qk + d->var0, d->snap, v + R_STATE, size[i] - R_STATE, err);
    }
    cs_cli_shared_free(&sh);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* The two stages (thesis §5.7; docs/kit.md "Kit optimization") */

/* The numbers of a set-up design shared between processes: E0, l0, whether F was evaluated at the
 * start, and that measure. */
enum { S_E0, S_LENGTH, S_HAVE, S_EVAL, S_COUNT = S_EVAL + CS_CLI_KIT_EVAL_SIZE };

/* Design i's preservation energy (its curved original deployed for the target; k: the run, this
 * process's designs on its threads at once), its numbers into v. */
static cs_status make_preserve(void *ctx, int i, double *v, cs_error *err)
{
    kit_run *k = ctx;
    kit_design *d = &k->d[i];
    double t0 = cs_clock_seconds();
    cs_status st = d->curved ? CS_OK : deploy_curved(d, err); /* (a sweep's earlier count deployed it) */
    if (st != CS_OK) return st;
    int64_t nj = cs_linkage_njoints(d->curved);
    double *target = cs_malloc(sizeof(double) * 3 * (size_t)(nj > 0 ? nj : 1));
    if (!target) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_linkage_joint_positions(d->curved, cs_linkage_state(d->curved), target);
    cs_kit_preserve_def pd = cs_kit_preserve_def_default();
    pd.w_target = k->a->w_target;
    pd.deploy = file_deployment(d, cs_kit_rational_linkage(d->r));
    d->pv = cs_kit_preserve_create(d->r, target, &pd, err);
    cs_free(target);
    if (!d->pv) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%s", err->message);
        return cs_error_set(err, err->status, "%s: %s", k->a->inputs[i], msg);
    }
    cs_kit_preserve_eval ev;
    memset(&ev, 0, sizeof ev);
    st = cs_kit_preserve_evaluate(d->pv, cs_kit_rational_q0(d->r), &ev, NULL, err);
    cs_kit_preserve_solve_stats(d->pv, &d->setup_solves, NULL);
    d->seconds[0] = cs_clock_seconds() - t0;
    v[S_E0] = cs_kit_preserve_energy0(d->pv), v[S_LENGTH] = cs_kit_preserve_length(d->pv), v[S_HAVE] = st == CS_OK;
    cs_cli_kit_eval_pack(&ev, v + S_EVAL);
    return st < CS_OK ? st : CS_OK;
}

/* Stage 1 over q̃ (k->qt), stage 2 over the parts; leaves the projection at the kit and every linkage
 * at its rest equilibrium from the kit. */
static cs_status optimize(kit_run *k, cs_error *err)
{
    int64_t size[KIT_MAX_DESIGNS];
    for (int i = 0; i < k->a->ninputs; ++i) size[i] = S_COUNT;
    cs_cli_shared sh = {0};
    cs_status st = cs_cli_mpi_designs(k->procs, k->a->threads, k->a->ninputs, size, make_preserve, k, &sh, err);
    cs_cli_kit_stages *s = &k->s;
    for (int i = 0; i < k->a->ninputs && st == CS_OK; ++i) {
        const double *v = cs_cli_mpi_values(&sh, i);
        s->energy0[i] = v[S_E0], s->length[i] = v[S_LENGTH], s->have[i][CS_CLI_KIT_AT_START] = v[S_HAVE] != 0;
        s->ev[i][CS_CLI_KIT_AT_START] = cs_cli_kit_eval_unpack(v + S_EVAL);
        /* (the designs of other processes: their rationalizations alone here) */
        s->designs[i] = k->d[i].pv ? cs_kit_preserve_design(k->d[i].pv) : cs_kit_design_elsewhere(k->d[i].r);
    }
    cs_cli_shared_free(&sh);
    if (st != CS_OK) return st;
    s->ndesigns = k->a->ninputs, s->inputs = k->a->inputs, s->threads = k->a->threads, s->procs = k->procs;
    s->own_designs = true;
    s->iterations[0] = k->a->iterations[0], s->iterations[1] = k->a->iterations[1];
    s->pr = k->pr, s->kit = k->kit ? k->a->kit : NULL;
    s->w_target = k->a->w_target, s->w_projection = k->a->w_projection;
    s->weight_rounds = k->a->weight_rounds, s->weight_growth = k->a->weight_growth, s->snap_steps = k->a->snap_steps;
    return cs_cli_kit_stages_run(s, k->qt, k->qk, &k->P, err);
}

/* A design's energies and deviation in kit.json. */
static void json_fields(void *ctx, int i, cs_atomic_file *f, cs_error *err)
{
    const kit_design *d = &((const kit_run *)ctx)->d[i];
    cs_atomic_printf(f, err, "      \"rest_energy\": %.17g,\n      \"deployed_energy\": %.17g,\n"
                             "      \"deviation\": %.17g,\n", d->rest_energy, d->energy, d->deviation);
}

static void write_json(const void *ctx, cs_atomic_file *f, cs_error *err)
{
    const kit_run *k = ctx;
    int64_t el0[KIT_MAX_DESIGNS], n[KIT_MAX_DESIGNS];
    int nparts[CS_KIT_NKINDS];
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) nparts[kind] = (int)cs_kit_projection_nparts(k->pr, (cs_kit_kind)kind);
    for (int i = 0; i < k->a->ninputs; ++i) el0[i] = k->d[i].el0, n[i] = cs_kit_rational_nelements(k->d[i].r);
    cs_cli_kit_json(f, err, k->pr, k->kit, k->P, k->el, k->nel, nparts, k->a->ninputs, k->a->inputs, el0, n,
                    json_fields, (void *)k);
}

/* Linear part index + 1 (end parts after them) on every rod vertex of design i's linkage: a
 * segment's vertices up to its corner belong to the element of its start joint, the rest to its
 * end joint's. */
static cs_status part_colours(const kit_run *k, int i, double *vals, cs_error *err)
{
    const kit_design *d = &k->d[i];
    cs_linkage *lk = cs_kit_rational_linkage(d->r);
    int64_t ns = cs_linkage_nsegments(lk), off = 0, n = cs_kit_rational_nelements(d->r);
    const int64_t *c = cs_kit_projection_assignment(k->pr);
    for (int64_t s = 0; s < ns; ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        int64_t nvx = cs_rod_nvertices(cs_linkage_segment_rod(lk, s));
        double xy[2];
        bool corner = cs_kit_rational_corner(d->r, s, xy);
        double part[2] = {0, 0};
        for (int64_t j = 0; j < n; ++j) {
            const cs_kit_element *e = &k->el[d->el0 + j];
            if (e->kind == CS_KIT_ANGULAR || e->rod != info.rod) continue;
            double v = (double)c[d->el0 + j] + 1 +
                       (e->kind == CS_KIT_END ? (double)cs_kit_projection_nparts(k->pr, CS_KIT_LINEAR) : 0);
            if (e->joint == info.joint_start) part[0] = v;
            if (e->joint == info.joint_end) part[1] = v;
        }
        if (info.joint_start < 0) part[0] = part[1];
        if (info.joint_end < 0) part[1] = part[0];
        for (int64_t v = 0; v < nvx; ++v) vals[off + v] = part[corner ? (2 * v >= nvx ? 1 : 0) : 0];
        off += nvx;
    }
    (void)err;
    return CS_OK;
}

/* The designs for the cut pieces (kit_fab.h). */
static void fab_designs(const kit_run *k, cs_cli_kit_fab_design *fd)
{
    for (int i = 0; i < k->a->ninputs; ++i) fd[i] = cs_cli_kit_fab_shell(k->a->inputs[i], k->d[i].df, k->d[i].r, k->d[i].el0);
}

static cs_status write_outputs(kit_run *k, cs_error *err)
{
    int nd = k->a->ninputs;
    cs_cli_kit_names names;
    cs_cli_kit_fab_design fd[KIT_MAX_DESIGNS];
    fab_designs(k, fd);
    cs_cli_kit_fab *fab;
    cs_atomic_dir *out = cs_cli_kit_fab_outputs(&k->a->fab, k->a->output, nd, fd, k->pr, k->el, k->optimize, &names,
                                                write_json, k, &fab, err);
    if (!out) return err->status;
    cs_status st = CS_OK;
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        cs_linkage *lk = cs_kit_rational_linkage(k->d[i].r);
        double *vals = cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(lk));
        if (!vals) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        if (st == CS_OK) st = part_colours(k, i, vals, err);
        char sub[160];
        snprintf(sub, sizeof sub, "%s from its parts: %.3g %% from the curved design", k->a->inputs[i],
                 100 * k->d[i].deviation);
        cs_linkage_picture_def pd = cs_linkage_picture_def_default();
        pd.title = "kit of parts", pd.subtitle = sub, pd.scalar_label = "part (linear 1.., end after)";
        pd.scalar_unit = 1, pd.scalar_min = 0, pd.scalar_floor = 1;
        if (st == CS_OK) st = cs_linkage_picture_png(cs_atomic_dir_file(out, i + 1), lk, vals, &pd, err);
        cs_free(vals);
    }
    if (st == CS_OK && k->optimize) st = cs_cli_kit_write_report(&k->s, cs_atomic_dir_file(out, nd + 1), err);
    if (st == CS_OK && k->optimize) st = cs_cli_kit_write_history(&k->s, cs_atomic_dir_file(out, nd + 2), err);
    if (st == CS_OK) st = cs_cli_kit_fab_write(fab, out, names.more, err);
    if (st == CS_OK) st = cs_atomic_dir_commit(&out, err);
    else cs_atomic_dir_abort(&out);
    if (st == CS_OK) cs_cli_kit_fab_summary(fab, k->a->output);
    cs_cli_kit_fab_destroy(&fab);
    return st;
}

/* --verbose: this process's designs (set up, evaluated in the stages and rebuilt here) and the
 * equilibrium solves of their preservation energies in the set-up and in the stages. */
static void process_line(const kit_run *k)
{
    int64_t setup[KIT_MAX_DESIGNS] = {0}, solves[KIT_MAX_DESIGNS] = {0};
    double seconds[KIT_MAX_DESIGNS][2] = {{0}};
    for (int i = k->first; i < k->end; ++i) {
        if (k->d[i].pv) cs_kit_preserve_solve_stats(k->d[i].pv, &solves[i], NULL);
        setup[i] = k->d[i].setup_solves, seconds[i][0] = k->d[i].seconds[0], seconds[i][1] = k->d[i].seconds[1];
    }
    cs_cli_mpi_process_line(k->procs, k->first, k->end, k->a->ninputs, k->a->inputs, setup, solves,
                            (const double(*)[2])seconds);
}

static int run(kit_run *k)
{
    cs_error err;
    cs_error_clear(&err);
    cs_cli_mpi_block(k->procs, k->a->ninputs, &k->first, &k->end);
    cs_status st = load_designs(k, &err);
    cs_cli_kit_fab_design fd[KIT_MAX_DESIGNS];
    if (st == CS_OK) fab_designs(k, fd), st = cs_cli_kit_fab_check(&k->a->fab, k->a->ninputs, fd, &err);
    cs_kit_projection_def pd = cs_kit_projection_def_default();
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) pd.nparts[kind] = k->a->parts[kind];
    pd.seed = (uint64_t)k->a->seed, pd.weight = k->a->w_projection;
    if (st == CS_OK) {
        k->pr = k->a->kit ? cs_cli_kit_onto(k->a->kit, k->a->inputs[0], k->nv, k->nel, k->el, k->a->w_projection, k->qt,
                                            &k->kit, &err)
                          : cs_kit_projection_create(k->nv, k->nel, k->el, &pd, &err);
        st = k->pr ? CS_OK : err.status;
    }
    if (st == CS_OK) st = cs_kit_projection_solve(k->pr, k->qt, &k->P, &err);
    bool quiet = k->procs->rank != 0;
    if (st == CS_NOT_CONVERGED && !quiet) fprintf(stderr, "cshell: kit: warning: %s\n", err.message);
    if (st == CS_NOT_CONVERGED) st = CS_OK;
    k->optimize = k->a->iterations[0] > 0 || k->a->iterations[1] > 0 || k->kit;
    if (st == CS_OK && k->optimize) st = optimize(k, &err);
    if (st == CS_OK && !k->optimize) cs_kit_projection_apply(k->pr, k->qt, k->qk);
    int code = CS_EXIT_OK;
    if (st == CS_OK) st = realize_all(k, &err);
    for (int i = 0; i < k->a->ninputs && st == CS_OK; ++i) {
        const kit_design *d = &k->d[i];
        double yv = cs_linkage_stiffness_volume(cs_kit_rational_linkage(d->r));
        if (!quiet)
            fprintf(stderr, "kit: %s: %lld elements, %lld corners by the compromise; assembly energy %.3g J "
                "(%.3g Y V0), deployed energy %.4g J, deployed joints %.3g %% of the diagonal from the curved design%s\n",
                k->a->inputs[i], (long long)cs_kit_rational_nelements(d->r), (long long)cs_kit_rational_fallbacks(d->r),
                d->rest_energy, d->rest_energy / yv, d->energy, 100 * d->deviation,
                d->deploy_status == CS_OK ? "" : d->deploy_status == CS_NOT_POSDEF ? " (unstable)" : " (not converged)");
        if (k->kit && k->s.have[i][CS_CLI_KIT_AT_START] && !quiet)
            fprintf(stderr, "kit: %s onto %s: deployed joints %.3g %% of the diagonal from the curved design before "
                    "(rationalized), %.3g %% after (on the kit's parts)\n", k->a->inputs[i], k->a->kit,
                    100 * k->s.ev[i][CS_CLI_KIT_AT_START].deviation, 100 * d->deviation);
        if (d->deploy_status == CS_NOT_POSDEF && code == CS_EXIT_OK) code = CS_EXIT_UNSTABLE;
        else if (d->deploy_status > CS_OK && d->deploy_status != CS_NOT_POSDEF) code = CS_EXIT_NOT_CONVERGED;
    }
    if (st == CS_OK && !quiet) st = write_outputs(k, &err);
    if (st != CS_OK) {
        if (!quiet) cs_cli_error("%s", err.message);
        return cs_cli_exit_code(st);
    }
    if (k->a->verbose) process_line(k);
    if (!quiet)
        fprintf(stderr, "kit: %lld elements of %d design%s onto %d linear, %d end and %d angular parts: projection energy "
            "%.4g (length scale %.4g m) -> %s\n", (long long)k->nel, k->a->ninputs, k->a->ninputs > 1 ? "s" : "",
            (int)cs_kit_projection_nparts(k->pr, CS_KIT_LINEAR), (int)cs_kit_projection_nparts(k->pr, CS_KIT_END),
            (int)cs_kit_projection_nparts(k->pr, CS_KIT_ANGULAR), k->P,
            cs_kit_projection_length_scale(k->pr), k->a->output);
    return code;
}

/* Free a run; with keep (a sweep's), its designs' files and curved deployments go there instead. */
static void free_run(kit_run *k)
{
    cs_cli_kit_stages_free(&k->s);
    for (int i = 0; i < k->a->ninputs; ++i) {
        kit_design *d = &k->d[i];
        cs_kit_preserve_destroy(&d->pv);
        cs_kit_rational_destroy(&d->r);
        cs_linkage_snapshot_destroy(&d->snap);
        if (k->keep) {
            k->keep[i].df = d->df, k->keep[i].lf = d->lf, k->keep[i].curved = d->curved;
            continue;
        }
        cs_linkage_destroy(&d->curved);
        cs_linkage_file_destroy(&d->lf);
        cs_design_file_destroy(&d->df);
    }
    cs_kit_projection_destroy(&k->pr);
    cs_kit_file_destroy(&k->kit);
    cs_free(k->qt), cs_free(k->qk), cs_free(k->el);
}

/* A kit's row of the sweep (kit_sweep.h) from its run, the outputs written. */
static void sweep_row(const kit_run *k, cs_cli_kit_sweep_row *row)
{
    int nd = k->a->ninputs;
    int64_t el0[KIT_MAX_DESIGNS], n[KIT_MAX_DESIGNS];
    double dev[KIT_MAX_DESIGNS];
    for (int i = 0; i < nd; ++i) el0[i] = k->d[i].el0, n[i] = cs_kit_rational_nelements(k->d[i].r), dev[i] = k->d[i].deviation;
    cs_cli_kit_sweep_fill(row, &k->s, k->optimize, k->a->iterations, k->pr, k->el, k->nel, nd, el0, n, dev);
}

/* One kit of a's designs (row: its sweep row when not NULL and the outputs were written; keep: a
 * sweep's designs, NULL for one kit). */
static int kit_once(const kit_args *a, const cs_cli_procs *procs, kit_design *keep, cs_cli_kit_sweep_row *row)
{
    kit_run k;
    memset(&k, 0, sizeof k);
    k.a = a, k.procs = procs, k.keep = keep;
    int code = run(&k);
    if (row && (code == CS_EXIT_OK || code == CS_EXIT_UNSTABLE || code == CS_EXIT_NOT_CONVERGED)) sweep_row(&k, row);
    free_run(&k);
    return code;
}

/* --sweep: the kit's arguments and processes for every count, and what the counts share: the
 * designs' files and their curved originals deployed (docs/kit.md "Sweeping the number of parts"). */
typedef struct sweep_ctx {
    const kit_args *a;
    const cs_cli_procs *procs;
    kit_design keep[KIT_MAX_DESIGNS];
} sweep_ctx;

static int64_t sweep_linear_elements(void *ctx, cs_error *err)
{
    sweep_ctx *c = ctx;
    kit_run k;
    memset(&k, 0, sizeof k);
    k.a = c->a, k.procs = c->procs, k.keep = c->keep;
    int64_t n = 0;
    if (load_designs(&k, err) != CS_OK) n = -1;
    for (int64_t j = 0; n >= 0 && j < k.nel; ++j) n += k.el[j].kind == CS_KIT_LINEAR;
    free_run(&k);
    return n;
}

static int sweep_run(void *ctx, int linear_parts, const char *dir, cs_cli_kit_sweep_row *row)
{
    sweep_ctx *c = ctx;
    kit_args b = *c->a;
    b.parts[CS_KIT_LINEAR] = linear_parts, b.output = dir, b.sweep = NULL;
    return cs_cli_mpi_exit_code(c->procs, kit_once(&b, c->procs, c->keep, row));
}

/* --project: the kit's designs of the design's structure family (a usage error otherwise; a kit
 * without designs takes either). */
static int check_kit_family(const kit_args *a, bool grid)
{
    cs_error err;
    cs_kit_file *kit = cs_kit_file_load(a->kit, &err);
    if (!kit) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    const char *s = cs_kit_file_structure(kit);
    bool kit_grids = s && !strcmp(s, "orthogonal"), same = !s || kit_grids == grid;
    cs_kit_file_destroy(&kit);
    if (same) return CS_EXIT_OK;
    return cs_cli_usage_error("kit", "--project %s --kit %s: %s onto a kit of %s (one kit is of one structure family)",
                              a->inputs[0], a->kit, grid ? "an orthogonal grid (cshell.ortho/1)" : "a C-shell design",
                              grid ? "C-shell designs" : "orthogonal grids");
}

/* --sweep on orthogonal grids: each count a kit of the grids as cs_cli_kit_ortho makes it (ctx: the
 * grids' arguments; nothing carried between counts, docs/kit.md "Sweeping the number of parts"). */
static int64_t ortho_linear_elements(void *ctx, cs_error *err)
{
    return cs_cli_kit_ortho_linear_elements(ctx, err);
}

static int ortho_sweep_run(void *ctx, int linear_parts, const char *dir, cs_cli_kit_sweep_row *row)
{
    cs_cli_kit_ortho_args b = *(const cs_cli_kit_ortho_args *)ctx;
    int parts[CS_KIT_NKINDS];
    memcpy(parts, b.parts, sizeof parts);
    parts[CS_KIT_LINEAR] = linear_parts;
    b.parts = parts, b.output = dir, b.row = row;
    return cs_cli_mpi_exit_code(b.procs, cs_cli_kit_ortho(&b));
}

/* The output directory checked before any computation (a kit runs for minutes before it writes):
 * one replaceable as a whole, or with --sweep the sweep's (kit_sweep.h); on rank 0, which writes,
 * its exit code agreed by every process. */
static int check_outputs(const kit_args *a, const cs_cli_procs *procs)
{
    int code = CS_EXIT_OK;
    if (procs->rank == 0 && a->sweep) {
        cs_cli_kit_sweep_def sd = {a->sweep, a->output, a->given[K_RESUME], true, a->parts[CS_KIT_END],
                                   a->parts[CS_KIT_ANGULAR], NULL, NULL, NULL};
        code = cs_cli_kit_sweep_outputs(&sd);
    } else if (procs->rank == 0) {
        cs_error err;
        cs_error_clear(&err);
        cs_status st = cs_atomic_dir_check(a->output, &err);
        if (st != CS_OK) cs_cli_error("%s", err.message), code = cs_cli_exit_code(st);
    }
    return cs_cli_mpi_exit_code(procs, code);
}

int cs_cmd_kit(int argc, char **argv)
{
    kit_args a;
    memset(&a, 0, sizeof a);
    a.parts[CS_KIT_LINEAR] = 8, a.parts[CS_KIT_END] = 2, a.parts[CS_KIT_ANGULAR] = 5;
    a.seed = 1, a.stiffness = 1e3, a.w_target = 1e4, a.w_projection = 1000;
    a.weight_growth = cs_kit_opt_def_default().weight_growth, a.snap_steps = cs_kit_opt_def_default().snap_steps;
    a.fab = cs_cli_kit_fab_args_default();
    int code = parse(argc, argv, &a);
    if (code != CS_EXIT_OK) return code < 0 ? CS_EXIT_OK : code;
    bool grids = cs_ortho_file_is(a.inputs[0]);
    for (int i = 1; i < a.ninputs; ++i)
        if (cs_ortho_file_is(a.inputs[i]) != grids && access(a.inputs[i], R_OK) == 0)
            return cs_cli_usage_error("kit", "%s, %s: one kit takes designs of one structure family (C-shell designs or "
                                             "orthogonal grids, cshell.ortho/1), not both", a.inputs[0], a.inputs[i]);
    if (a.kit && (code = check_kit_family(&a, grids)) != CS_EXIT_OK) return code;
    cs_cli_procs procs;
    if (!cs_cli_mpi_start(&argc, &argv, &procs)) return CS_EXIT_INTERNAL;
    if (a.threads == 0) {
        /* one design per core, the node's cores shared by its processes (docs/kit.md "Running on a
         * cluster" measures it) */
        long cores = sysconf(_SC_NPROCESSORS_ONLN) / procs.local;
        a.threads = cores < 1 ? 1 : cores > 256 ? 256 : (int)cores;
    }
    if ((code = check_outputs(&a, &procs)) != CS_EXIT_OK) {
        cs_cli_mpi_stop(&procs);
        return code;
    }
    if (grids) {
        cs_cli_kit_ortho_args oa = {a.ninputs, a.inputs, a.output, a.parts, a.seed, a.stiffness, a.w_target,
                                    a.w_projection, a.iterations, a.threads, &procs, &a.fab, NULL, a.kit, a.verbose,
                                    a.weight_rounds, a.weight_growth, a.snap_steps};
        if (a.sweep) {
            cs_cli_kit_sweep_def sd = {a.sweep, a.output, a.given[K_RESUME], procs.rank == 0, a.parts[CS_KIT_END],
                                       a.parts[CS_KIT_ANGULAR], ortho_linear_elements, ortho_sweep_run, &oa};
            code = cs_cli_kit_sweep(&sd);
        } else {
            code = cs_cli_kit_ortho(&oa);
        }
        code = cs_cli_mpi_exit_code(&procs, code);
        cs_cli_mpi_stop(&procs);
        return code;
    }
    if (a.sweep) {
        sweep_ctx *c = cs_calloc(1, sizeof *c);
        if (!c) {
            cs_cli_error("out of memory");
            code = CS_EXIT_INTERNAL;
        } else {
            c->a = &a, c->procs = &procs;
            cs_cli_kit_sweep_def sd = {a.sweep, a.output, a.given[K_RESUME], procs.rank == 0, a.parts[CS_KIT_END],
                                       a.parts[CS_KIT_ANGULAR], sweep_linear_elements, sweep_run, c};
            code = cs_cli_kit_sweep(&sd);
            for (int i = 0; i < a.ninputs; ++i) {
                cs_linkage_destroy(&c->keep[i].curved);
                cs_linkage_file_destroy(&c->keep[i].lf);
                cs_design_file_destroy(&c->keep[i].df);
            }
            cs_free(c);
        }
    } else {
        code = kit_once(&a, &procs, NULL, NULL);
    }
    code = cs_cli_mpi_exit_code(&procs, code);
    cs_cli_mpi_stop(&procs);
    return code;
}
