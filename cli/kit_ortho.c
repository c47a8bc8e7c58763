/* `cshell kit` on orthogonal gridshells (thesis §5.6 "Orthogonal Grids"; docs/kit.md): each
 * cshell.ortho/1 input laid out on its surface and solved (F = 1 plus its fit), the elements of all
 * of them projected together onto linear, end and angular parts, optionally the two stages of §5.7
 * (cli/kit_stages.h), each grid rebuilt from its parts and solved again near its surface; kit.json
 * and designK.png coloured by the distance to S, with a stage report.json and history.csv. Under
 * mpirun every process lays out every grid (the geometry of its elements, cheap) but solves only
 * its block (cs_cli_mpi_block), as for C-shells: the set-up's E0, l0 and F and the rebuilt grid's
 * F, energy and state go to every process (rank 0 writes; docs/kit.md "Running on a cluster"). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "kit_common.h"
#include "kit_ortho.h"
#include "kit_stages.h"

/* One grid of the kit. */
typedef struct ortho_design {
    cs_ortho_file *file;
    cs_kit_ortho *grid;
    int64_t var0, el0;                 /* its first entry of the joint q̃ and of the joint elements */
    cs_kit_preserve_eval ev[2];       /* F at its own q̃ and from the kit (cs_kit_ortho_design) */
    cs_kit_ortho_eval eq;             /* the equilibrium from the kit (elsewhere: its energy alone) */
    double energy0, length;           /* E0 (J) and l0 (m) of its set-up */
    int64_t setup_solves;             /* the equilibrium solves of its set-up (here) */
    double seconds[2];                /* wall time of its set-up and of its rebuild here (--verbose) */
    cs_linkage_snapshot *snap;        /* its state from the parts, shared with rank 0 */
} ortho_design;

typedef struct ortho_run {
    const cs_cli_kit_ortho_args *a;
    ortho_design *d;
    cs_kit_element *el;
    double *qt, *qk, P;
    int64_t nv, nel;
    cs_kit_projection *pr;
    cs_kit_file *kit; /* --project: the kit whose parts are fixed */
    bool optimize; /* a stage asked for */
    int first, end; /* the grids this process solves (set up, evaluates in the stages, rebuilds) */
    cs_cli_kit_stages s;
} ortho_run;

/* err's message as "<file>: <what><message>" with status st. */
static cs_status prefixed(cs_error *err, cs_status st, const char *file, const char *what)
{
    char msg[sizeof err->message];
    snprintf(msg, sizeof msg, "%s", err->message);
    return cs_error_set(err, st, "%s: %s%s", file, what, msg);
}

/* F of grid d at q̃ from its warm start (the stages' view of it). */
static cs_status evaluate(ortho_design *d, const double *qt, cs_kit_preserve_eval *ev, cs_error *err)
{
    cs_kit_design des = cs_kit_ortho_design(d->grid);
    return des.family->evaluate(des.self, qt, ev, NULL, err);
}

/* The numbers of a set-up grid shared between processes: E0, l0 and F at its own q̃. */
enum { G_E0, G_LENGTH, G_EVAL, G_COUNT = G_EVAL + CS_CLI_KIT_EVAL_SIZE };

/* Grid i's solve at its own q̃ (the start of its preservation energy; k: the run, this process's
 * grids on its threads at once), its numbers into v. */
static cs_status setup_grid(void *ctx, int i, double *v, cs_error *err)
{
    ortho_run *k = ctx;
    ortho_design *d = &k->d[i];
    double t0 = cs_clock_seconds();
    cs_kit_ortho_preserve_def pd = cs_kit_ortho_preserve_def_default();
    pd.w_target = k->a->w_target;
    cs_status st = cs_kit_ortho_preserve_start(d->grid, &pd, err);
    if (st == CS_OK) st = evaluate(d, cs_kit_rational_q0(cs_kit_ortho_rational(d->grid)), &d->ev[0], err);
    cs_kit_ortho_eval eq;
    if (st == CS_OK) st = cs_kit_ortho_measure(d->grid, &eq, err);
    if (st != CS_OK) return prefixed(err, st, k->a->inputs[i], "");
    if (k->optimize) cs_kit_ortho_preserve_follow(d->grid, true); /* the stages follow the warm starts */
    cs_kit_design des = cs_kit_ortho_design(d->grid);
    des.family->solve_stats(des.self, &d->setup_solves, NULL);
    d->seconds[0] = cs_clock_seconds() - t0;
    v[G_E0] = cs_kit_ortho_preserve_energy0(d->grid), v[G_LENGTH] = eq.length;
    cs_cli_kit_eval_pack(&d->ev[0], v + G_EVAL);
    return CS_OK;
}

/* Every grid set up by the process that solves it, its numbers on every process. */
static cs_status setup_all(ortho_run *k, cs_error *err)
{
    int nd = k->a->ninputs;
    int64_t size[CS_CLI_KIT_MAX_DESIGNS];
    for (int i = 0; i < nd; ++i) size[i] = G_COUNT;
    cs_cli_shared sh = {0};
    cs_status st = cs_cli_mpi_designs(k->a->procs, k->a->threads, nd, size, setup_grid, k, &sh, err);
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        const double *v = cs_cli_mpi_values(&sh, i);
        k->d[i].energy0 = v[G_E0], k->d[i].length = v[G_LENGTH];
        k->d[i].ev[0] = cs_cli_kit_eval_unpack(v + G_EVAL);
    }
    cs_cli_shared_free(&sh);
    return st;
}

/* Load and lay out every grid (its elements; solved by setup_all); the concatenated q̃ and elements. */
static cs_status load_grids(ortho_run *k, cs_error *err)
{
    const cs_cli_kit_ortho_args *a = k->a;
    for (int i = 0; i < a->ninputs; ++i) {
        ortho_design *d = &k->d[i];
        if (!(d->file = cs_ortho_file_load(a->inputs[i], err))) return err->status;
        cs_kit_ortho_def def = cs_ortho_file_def(d->file);
        def.rational.corner_stiffness = a->stiffness;
        if (!(d->grid = cs_kit_ortho_create(cs_ortho_file_surface(d->file), &def, err)))
            return prefixed(err, err->status, a->inputs[i], "");
        cs_kit_rational *r = cs_kit_ortho_rational(d->grid);
        d->var0 = k->nv, d->el0 = k->nel;
        k->nv += cs_kit_rational_nvars(r), k->nel += cs_kit_rational_nelements(r);
    }
    k->qt = cs_malloc(sizeof(double) * 2 * (size_t)k->nv);
    k->el = cs_malloc(sizeof *k->el * (size_t)k->nel);
    if (!k->qt || !k->el) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    k->qk = k->qt + k->nv;
    cs_kit_rational *r[CS_CLI_KIT_MAX_DESIGNS];
    int64_t var0[CS_CLI_KIT_MAX_DESIGNS], el0[CS_CLI_KIT_MAX_DESIGNS];
    for (int i = 0; i < a->ninputs; ++i)
        r[i] = cs_kit_ortho_rational(k->d[i].grid), var0[i] = k->d[i].var0, el0[i] = k->d[i].el0;
    cs_cli_kit_concat(a->ninputs, r, var0, el0, k->qt, k->el);
    return CS_OK;
}

/* A grid's preservation energy, its terms and deviation in kit.json. */
static void json_fields(void *ctx, int i, cs_atomic_file *f, cs_error *err)
{
    const ortho_design *d = &((const ortho_run *)ctx)->d[i];
    cs_atomic_printf(f, err, "      \"structure\": \"orthogonal\",\n      \"F_start\": %.17g,\n      \"F\": %.17g,\n"
                             "      \"energy_term\": %.17g,\n      \"target_term\": %.17g,\n"
                             "      \"energy\": %.17g,\n      \"deviation\": %.17g,\n",
                     d->ev[0].F, d->ev[1].F, d->ev[1].energy_term, d->ev[1].target_term, d->eq.energy, d->ev[1].deviation);
}

static void write_json(const void *ctx, cs_atomic_file *f, cs_error *err)
{
    const ortho_run *k = ctx;
    int64_t el0[CS_CLI_KIT_MAX_DESIGNS], n[CS_CLI_KIT_MAX_DESIGNS];
    for (int i = 0; i < k->a->ninputs; ++i)
        el0[i] = k->d[i].el0, n[i] = cs_kit_rational_nelements(cs_kit_ortho_rational(k->d[i].grid));
    int nparts[CS_KIT_NKINDS];
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) nparts[kind] = (int)cs_kit_projection_nparts(k->pr, (cs_kit_kind)kind);
    cs_cli_kit_json(f, err, k->pr, k->kit, k->P, k->el, k->nel, nparts, k->a->ninputs, k->a->inputs, el0, n, json_fields,
                    (void *)k);
}

/* Distance to S (mm) of every rod vertex of grid d at its equilibrium, the joint edges' ends past
 * a boundary joint taking their neighbour's. */
static cs_status distances(const ortho_design *d, double *vals, cs_error *err)
{
    cs_linkage *lk = cs_kit_rational_linkage(cs_kit_ortho_rational(d->grid));
    cs_trimesh *m = cs_surface_mesh(cs_ortho_file_surface(d->file), 256, 256, err);
    if (!m) return err->status;
    int64_t N = cs_ortho_file_def(d->file).edges_per_segment, k = 0;
    cs_status st = cs_linkage_von_mises_count(lk) == cs_linkage_nsegments(lk) * (N + 1)
                       ? CS_OK
                       : cs_error_set(err, CS_ERR_NUMERIC, "kit: the picture's values are not one per rod vertex");
    for (int64_t s = 0; s < cs_linkage_nsegments(lk) && st == CS_OK; ++s) {
        const double *x = cs_linkage_segment_state(lk, s);
        for (int64_t v = 0; v <= N && st == CS_OK; ++v) {
            cs_trimesh_hit hit;
            st = cs_trimesh_closest(m, x + 3 * (v == 0 ? 1 : v == N ? N - 1 : v), &hit, err);
            vals[k++] = 1e3 * sqrt(hit.sqdist);
        }
    }
    cs_trimesh_destroy(&m);
    return st;
}

/* The grids for the cut pieces (kit_fab.h). */
static void fab_designs(const ortho_run *k, cs_cli_kit_fab_design *fd)
{
    for (int i = 0; i < k->a->ninputs; ++i)
        fd[i] = cs_cli_kit_fab_grid(k->a->inputs[i], k->d[i].file, cs_kit_ortho_rational(k->d[i].grid), k->d[i].el0);
}

static cs_status write_outputs(const ortho_run *k, cs_error *err)
{
    int nd = k->a->ninputs;
    cs_cli_kit_names names;
    cs_cli_kit_fab_design fd[CS_CLI_KIT_MAX_DESIGNS];
    fab_designs(k, fd);
    cs_cli_kit_fab *fab;
    cs_atomic_dir *out = cs_cli_kit_fab_outputs(k->a->fab, k->a->output, nd, fd, k->pr, k->el, k->optimize, &names,
                                                write_json, k, &fab, err);
    if (!out) return err->status;
    cs_status st = CS_OK;
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        cs_linkage *lk = cs_kit_rational_linkage(cs_kit_ortho_rational(k->d[i].grid));
        double *vals = cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(lk));
        if (!vals) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        if (st == CS_OK) st = distances(&k->d[i], vals, err);
        char sub[200];
        snprintf(sub, sizeof sub, "%s from its parts: F %.4g, joints %.3g %% of the diagonal from the surface (rms)",
                 k->a->inputs[i], k->d[i].ev[1].F, 100 * k->d[i].ev[1].deviation);
        cs_linkage_picture_def pd = cs_linkage_picture_def_default();
        pd.title = "kit of parts: orthogonal grid", pd.subtitle = sub, pd.scalar_label = "distance to the surface (mm)";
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

/* The two stages over the grids (as for C-shells, cli/kit_stages.h): k->qt optimized, k->qk from the
 * kit, every grid at its equilibrium from the kit. */
static cs_status optimize(ortho_run *k, cs_error *err)
{
    const cs_cli_kit_ortho_args *a = k->a;
    cs_cli_kit_stages *s = &k->s;
    s->ndesigns = a->ninputs, s->inputs = a->inputs, s->structure = "orthogonal", s->threads = a->threads;
    s->procs = a->procs, s->pr = k->pr, s->kit = a->kit, s->w_target = a->w_target, s->w_projection = a->w_projection;
    s->iterations[0] = a->iterations[0], s->iterations[1] = a->iterations[1];
    s->weight_rounds = a->weight_rounds, s->weight_growth = a->weight_growth, s->snap_steps = a->snap_steps;
    s->own_designs = true;
    for (int i = 0; i < a->ninputs; ++i) {
        ortho_design *d = &k->d[i];
        /* (the grids of other processes: their rationalizations alone here) */
        bool here = i >= k->first && i < k->end;
        s->designs[i] = here ? cs_kit_ortho_design(d->grid) : cs_kit_design_elsewhere(cs_kit_ortho_rational(d->grid));
        s->energy0[i] = d->energy0, s->length[i] = d->length;
        s->ev[i][CS_CLI_KIT_AT_START] = d->ev[0], s->have[i][CS_CLI_KIT_AT_START] = true;
    }
    return cs_cli_kit_stages_run(s, k->qt, k->qk, &k->P, err);
}

/* The numbers of a rebuilt grid shared between processes: its energy and F from the parts, then its
 * linkage's snapshot (rank 0 draws every grid as the process that rebuilt it left it). */
enum { B_ENERGY, B_EVAL, B_STATE = B_EVAL + CS_CLI_KIT_EVAL_SIZE };

/* Grid i rebuilt from its parts and solved from its warm start, its numbers into v. */
static cs_status rebuild_grid(void *ctx, int i, double *v, cs_error *err)
{
    ortho_run *k = ctx;
    ortho_design *d = &k->d[i];
    double t0 = cs_clock_seconds();
    cs_status st = evaluate(d, k->qk + d->var0, &d->ev[1], err);
    if (st == CS_OK) st = cs_kit_ortho_measure(d->grid, &d->eq, err);
    d->seconds[1] = cs_clock_seconds() - t0;
    if (st != CS_OK) return prefixed(err, st, k->a->inputs[i], "from its parts: ");
    v[B_ENERGY] = d->eq.energy;
    cs_cli_kit_eval_pack(&d->ev[1], v + B_EVAL);
    int64_t n;
    cs_linkage_snapshot_save(d->snap, cs_kit_rational_linkage(cs_kit_ortho_rational(d->grid)));
    const double *data = cs_linkage_snapshot_data(d->snap, &n);
    memcpy(v + B_STATE, data, sizeof(double) * (size_t)n);
    return CS_OK;
}

/* Every grid rebuilt by the process that set it up, its F and energy on every process and, on rank
 * 0 (which draws them), its linkage at its state from the parts. */
static cs_status rebuild_all(ortho_run *k, cs_error *err)
{
    int nd = k->a->ninputs;
    int64_t size[CS_CLI_KIT_MAX_DESIGNS];
    cs_status st = CS_OK;
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        ortho_design *d = &k->d[i];
        if (!(d->snap = cs_linkage_snapshot_create(cs_kit_rational_linkage(cs_kit_ortho_rational(d->grid)), err)))
            st = err->status;
        else cs_linkage_snapshot_data(d->snap, &size[i]), size[i] += B_STATE;
    }
    cs_cli_shared sh = {0};
    if (st == CS_OK) st = cs_cli_mpi_designs(k->a->procs, k->a->threads, nd, size, rebuild_grid, k, &sh, err);
    for (int i = 0; i < nd && st == CS_OK; ++i) {
        if (i >= k->first && i < k->end) continue;
        ortho_design *d = &k->d[i];
        const double *v = cs_cli_mpi_values(&sh, i);
        d->eq.energy = v[B_ENERGY], d->ev[1] = cs_cli_kit_eval_unpack(v + B_EVAL);
        if (k->a->procs->rank == 0)
            st = cs_cli_mpi_take_state(cs_kit_ortho_rational(d->grid), k->qk + d->var0, d->snap, v + B_STATE,
                                       size[i] - B_STATE, err);
    }
    cs_cli_shared_free(&sh);
    return st;
}

/* --verbose: this process's grids and the equilibrium solves of their set-up and of the stages. */
static void process_line(const ortho_run *k)
{
    int64_t setup[CS_CLI_KIT_MAX_DESIGNS] = {0}, solves[CS_CLI_KIT_MAX_DESIGNS] = {0};
    double seconds[CS_CLI_KIT_MAX_DESIGNS][2] = {{0}};
    for (int i = k->first; i < k->end; ++i) {
        cs_kit_design des = cs_kit_ortho_design(k->d[i].grid);
        des.family->solve_stats(des.self, &solves[i], NULL);
        setup[i] = k->d[i].setup_solves, seconds[i][0] = k->d[i].seconds[0], seconds[i][1] = k->d[i].seconds[1];
    }
    cs_cli_mpi_process_line(k->a->procs, k->first, k->end, k->a->ninputs, k->a->inputs, setup, solves,
                            (const double(*)[2])seconds);
}

static int run(ortho_run *k)
{
    const cs_cli_kit_ortho_args *a = k->a;
    cs_error err;
    cs_error_clear(&err);
    cs_cli_mpi_block(a->procs, a->ninputs, &k->first, &k->end);
    k->optimize = a->iterations[0] > 0 || a->iterations[1] > 0 || a->kit;
    cs_status st = load_grids(k, &err);
    cs_cli_kit_fab_design fd[CS_CLI_KIT_MAX_DESIGNS];
    if (st == CS_OK) fab_designs(k, fd), st = cs_cli_kit_fab_check(a->fab, a->ninputs, fd, &err);
    if (st == CS_OK) st = setup_all(k, &err);
    cs_kit_projection_def pd = cs_kit_projection_def_default();
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) pd.nparts[kind] = a->parts[kind];
    pd.seed = (uint64_t)a->seed, pd.weight = a->w_projection;
    if (st == CS_OK) {
        k->pr = a->kit ? cs_cli_kit_onto(a->kit, a->inputs[0], k->nv, k->nel, k->el, a->w_projection, k->qt, &k->kit, &err)
                       : cs_kit_projection_create(k->nv, k->nel, k->el, &pd, &err);
        st = k->pr ? CS_OK : err.status;
    }
    if (st == CS_OK) st = cs_kit_projection_solve(k->pr, k->qt, &k->P, &err);
    bool quiet = a->procs->rank != 0;
    if (st == CS_NOT_CONVERGED && !quiet) fprintf(stderr, "cshell: kit: warning: %s\n", err.message);
    if (st == CS_NOT_CONVERGED) st = CS_OK;
    if (st == CS_OK && k->optimize) st = optimize(k, &err);
    if (st == CS_OK && !k->optimize) cs_kit_projection_apply(k->pr, k->qt, k->qk);
    if (st == CS_OK) st = rebuild_all(k, &err);
    for (int i = 0; i < a->ninputs && st == CS_OK; ++i) {
        const ortho_design *d = &k->d[i];
        if (!quiet)
            fprintf(stderr, "kit: %s: orthogonal grid, %lld elements, %lld corners at the mid-parameter point; F %.4g "
                "-> %.4g from the parts (energy term %.4g, fit %.4g), joints %.3g %% of the diagonal from the surface "
                "(rms)\n", a->inputs[i], (long long)cs_kit_rational_nelements(cs_kit_ortho_rational(d->grid)),
                (long long)cs_kit_ortho_fallbacks(d->grid), d->ev[0].F, d->ev[1].F, d->ev[1].energy_term,
                d->ev[1].target_term, 100 * d->ev[1].deviation);
    }
    if (st == CS_OK && !quiet) st = write_outputs(k, &err);
    if (st != CS_OK) {
        if (!quiet) cs_cli_error("%s", err.message);
        return st == CS_NOT_CONVERGED ? CS_EXIT_NOT_CONVERGED : cs_cli_exit_code(st);
    }
    if (a->verbose) process_line(k);
    if (!quiet)
        fprintf(stderr, "kit: %lld elements of %d orthogonal grid%s onto %d linear, %d end and %d angular parts: "
            "projection energy %.4g (length scale %.4g m) -> %s\n", (long long)k->nel, a->ninputs,
            a->ninputs > 1 ? "s" : "", (int)cs_kit_projection_nparts(k->pr, CS_KIT_LINEAR),
            (int)cs_kit_projection_nparts(k->pr, CS_KIT_END), (int)cs_kit_projection_nparts(k->pr, CS_KIT_ANGULAR), k->P,
            cs_kit_projection_length_scale(k->pr), a->output);
    if (a->row) {
        int64_t el0[CS_CLI_KIT_MAX_DESIGNS], n[CS_CLI_KIT_MAX_DESIGNS];
        double dev[CS_CLI_KIT_MAX_DESIGNS];
        for (int i = 0; i < a->ninputs; ++i)
            el0[i] = k->d[i].el0, n[i] = cs_kit_rational_nelements(cs_kit_ortho_rational(k->d[i].grid)),
            dev[i] = k->d[i].ev[1].deviation;
        cs_cli_kit_sweep_fill(a->row, &k->s, k->optimize, a->iterations, k->pr, k->el, k->nel, a->ninputs, el0, n, dev);
    }
    return CS_EXIT_OK;
}

int cs_cli_kit_ortho(const cs_cli_kit_ortho_args *a)
{
    ortho_run k;
    memset(&k, 0, sizeof k);
    k.a = a;
    k.d = cs_calloc((size_t)a->ninputs, sizeof *k.d);
    int code = k.d ? run(&k) : CS_EXIT_INTERNAL;
    for (int i = 0; k.d && i < a->ninputs; ++i)
        cs_linkage_snapshot_destroy(&k.d[i].snap), cs_kit_ortho_destroy(&k.d[i].grid), cs_ortho_file_destroy(&k.d[i].file);
    cs_cli_kit_stages_free(&k.s);
    cs_kit_projection_destroy(&k.pr);
    cs_kit_file_destroy(&k.kit);
    cs_free(k.d), cs_free(k.qt), cs_free(k.el);
    return code;
}

int64_t cs_cli_kit_ortho_linear_elements(const cs_cli_kit_ortho_args *a, cs_error *err)
{
    int64_t n = 0;
    for (int i = 0; i < a->ninputs && n >= 0; ++i) {
        cs_ortho_file *file = cs_ortho_file_load(a->inputs[i], err);
        cs_kit_ortho_def def = file ? cs_ortho_file_def(file) : cs_kit_ortho_def_default();
        def.rational.corner_stiffness = a->stiffness;
        cs_kit_ortho *grid = file ? cs_kit_ortho_create(cs_ortho_file_surface(file), &def, err) : NULL;
        if (!grid) {
            if (file) prefixed(err, err->status, a->inputs[i], "");
            n = -1;
        }
        cs_kit_rational *r = grid ? cs_kit_ortho_rational(grid) : NULL;
        for (int64_t j = 0; r && j < cs_kit_rational_nelements(r); ++j) n += cs_kit_rational_elements(r)[j].kind == CS_KIT_LINEAR;
        cs_kit_ortho_destroy(&grid), cs_ortho_file_destroy(&file);
    }
    return n;
}
