/* Allocation failures: for every public creator and reader, each of its allocations is made to
 * fail in turn (n = 1, 2, … until a run needs no more than n - 1), and each time the call must
 * fail cleanly: status CS_ERR_NOMEM (returned and in the error report), no crash, no byte or
 * block left allocated once whatever it returned is destroyed, and no output file (target or
 * temporary) left behind by a writer. Calls that return a status are looped once more with err
 * NULL, where the status alone must say so. Inputs are small so that every loop stays fast.
 * CHOLMOD's and cairo's own allocations are not ours and are not injected. A failed shrinking
 * cs_realloc may be absorbed (the caller keeps the larger block); no other failure may.
 *
 * To find a failing allocation: CS_OOM_CASE=<part of a case name> runs only matching cases,
 * and CS_TEST_ALLOC_BACKTRACE=<n> prints the stack of the n-th allocation when it fails. */
#include "test_util.h"

#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cshell/cshell.h"
#include "linkage_net.h"
#include "test_alloc.h"

/* ---------------------------------------------------------------------------------- */
/* The loop */

/* One operation under test: setup (not injected, may be NULL) makes what the calls need, run
 * makes the calls and destroys what they return, teardown (may be NULL) destroys what setup
 * made. */
typedef struct oom_case {
    const char *name;
    void (*setup)(void *ctx);
    cs_status (*run)(void *ctx, cs_error *err);
    void (*teardown)(void *ctx);
    const char *dir; /* when set: a directory the run writes into, empty after a failed run */
    long ends;       /* > 0: fail only the first and the last ends allocations (the ones between are
                        the allocations of a call that another case loops over) */
    bool bare;       /* run returns the status of the calls: looped once more with err NULL, where
                        that status alone must say CS_ERR_NOMEM */
} oom_case;

/* Entries of dir other than . and .. */
static int dir_entries(const char *dir, char *first, size_t len)
{
    DIR *d = opendir(dir);
    if (!d) fail_msg("cannot open %s", dir);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
            if (!n++) snprintf(first, len, "%s", e->d_name);
        }
    closedir(d);
    return n;
}

/* Remove the plain files of dir. */
static void dir_clear(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char path[512];
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            unlink(path);
        }
    closedir(d);
}

/* One run with the n-th allocation failing (n = 0: none), checked; true when the failure happened
 * (*calls: the allocations of the run). bare: err NULL. */
static bool oom_run(const oom_case *c, void *ctx, long n, bool bare, long *calls)
{
    if (c->dir) dir_clear(c->dir);
    cs_alloc_stats s0 = cs_alloc_stats_get();
    if (c->setup) c->setup(ctx);
    cs_error err;
    cs_error_clear(&err);
    test_alloc_fail_at(n);
    cs_status st = c->run(ctx, bare ? NULL : &err);
    bool failed = test_alloc_failed(), shrink = test_alloc_failed_shrink();
    *calls = test_alloc_calls();
    test_alloc_fail_at(0);
    if (c->teardown) c->teardown(ctx);
    const char *mode = bare ? " (err NULL)" : "";
    cs_alloc_stats s1 = cs_alloc_stats_get();
    if (s1.bytes != s0.bytes || s1.blocks != s0.blocks)
        fail_msg("%s%s: allocation %ld failed (%s: %s): %zd bytes in %lld blocks leaked", c->name, mode, n,
                 cs_status_name(st), err.message, (ssize_t)(s1.bytes - s0.bytes), (long long)(s1.blocks - s0.blocks));
    if (!failed) {
        if (st != CS_OK)
            fail_msg("%s%s: no allocation failed, got %s: %s", c->name, mode, cs_status_name(st), err.message);
        return false;
    }
    if (st == CS_OK && shrink) return true; /* the larger block was kept */
    if (st != CS_ERR_NOMEM || (!bare && err.status != CS_ERR_NOMEM))
        fail_msg("%s%s: allocation %ld failed, got %s (error %s: '%s')", c->name, mode, n, cs_status_name(st),
                 cs_status_name(err.status), err.message);
    if (!bare && !err.message[0]) fail_msg("%s: allocation %ld failed without a message", c->name, n);
    char left[256];
    if (c->dir && dir_entries(c->dir, left, sizeof left))
        fail_msg("%s%s: allocation %ld failed, but '%s' was left in the output directory", c->name, mode, n, left);
    return true;
}

/* Fail the n-th allocation for n = 1, 2, … until a run completes without the injected failure
 * (with c->ends > 0: only the first and the last c->ends allocations of a counted run), with an
 * error report and, for c->bare, without; returns the number of allocations of a complete run. */
static long oom_loop(const oom_case *c, void *ctx)
{
    enum { MAX_RUNS = 100000 };
    const char *only = getenv("CS_OOM_CASE");
    if (only && !strstr(c->name, only)) return 0;
    test_alloc_install();
    double t0 = cs_clock_seconds();
    long calls = 0;
    for (int bare = 0; bare <= (int)c->bare; ++bare) {
        if (c->ends > 0) {
            oom_run(c, ctx, 0, bare, &calls); /* counted, nothing fails */
            long m;
            for (long n = 1; n <= calls; n = n == c->ends && calls - c->ends > n ? calls - c->ends + 1 : n + 1)
                if (!oom_run(c, ctx, n, bare, &m)) fail_msg("%s: allocation %ld did not happen", c->name, n);
        } else {
            for (long n = 1; oom_run(c, ctx, n, bare, &calls); ++n)
                if (n == MAX_RUNS) fail_msg("%s: more than %d allocations", c->name, (int)MAX_RUNS);
        }
    }
    test_alloc_uninstall();
    printf("    %-44s %6ld allocations%s%s (%.2f s)\n", c->name, calls, c->ends > 0 ? ", first and last failed" : "",
           c->bare ? ", also with err NULL" : "", cs_clock_seconds() - t0);
    return calls;
}

/* Every test ends with the plain allocator, also when it failed half-way. */
static int oom_teardown(void **state)
{
    (void)state;
    test_alloc_fail_at(0);
    test_alloc_uninstall();
    return 0;
}

/* A fresh directory for output files (removed with oom_dir_remove). */
static void oom_dir_make(char *dir, size_t len)
{
    snprintf(dir, len, "/tmp/cshell_oom_XXXXXX");
    if (!mkdtemp(dir)) fail_msg("mkdtemp failed");
}

static void oom_dir_remove(const char *dir)
{
    dir_clear(dir);
    rmdir(dir);
}

/* Pointer results: NULL means failure, with the status in err. */
#define OOM_RETURN_OBJECT(expr, destroy)                                                     \
    do {                                                                                     \
        void *oom_obj_ = (expr);                                                             \
        if (!oom_obj_) return err->status != CS_OK ? err->status : CS_ERR_INVALID;          \
        destroy(&oom_obj_);                                                                  \
        return CS_OK;                                                                        \
    } while (0)

/* ---------------------------------------------------------------------------------- */
/* Rods, rod problems, Newton */

typedef struct rod_ctx {
    double pts[3 * 9];
    cs_rod_edge_props props[8];
    cs_rod_def def;
    cs_rod *rod;
    cs_rod_problem *problem;
    cs_stress_material mats[8]; /* every edge: one section */
    double x[9 * 3 + 8], vm[9];
} rod_ctx;

static void rod_ctx_init(rod_ctx *c)
{
    memset(c, 0, sizeof *c);
    for (int i = 0; i < 9; ++i) c->pts[3 * i] = 0.1 * i, c->pts[3 * i + 1] = 0.01 * i * i, c->pts[3 * i + 2] = 0;
    for (int j = 0; j < 8; ++j) c->props[j] = (cs_rod_edge_props){1e3, {1e-2, 0, 2e-2}, 5e-3, 0.1};
    c->def = cs_rod_def_default();
    c->def.nv = 9, c->def.rest_points = c->pts, c->def.props = c->props;
}

static void rod_setup(void *ctx)
{
    rod_ctx *c = ctx;
    cs_error err;
    c->rod = cs_rod_create(&c->def, &err);
    if (!c->rod) fail_msg("cs_rod_create: %s", err.message);
}

static void rod_teardown(void *ctx)
{
    rod_ctx *c = ctx;
    cs_rod_problem_destroy(&c->problem);
    cs_rod_destroy(&c->rod);
}

static void rod_destroy_any(void **p) { cs_rod_destroy((cs_rod **)p); }
static void sparse_destroy_any(void **p) { cs_sparse_destroy((cs_sparse **)p); }
static void problem_destroy_any(void **p) { cs_rod_problem_destroy((cs_rod_problem **)p); }

static cs_status run_rod_create(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_rod_create(&((rod_ctx *)ctx)->def, err), rod_destroy_any);
}

static cs_status run_rod_clone(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_rod_clone(((rod_ctx *)ctx)->rod, err), rod_destroy_any);
}

static cs_status run_rod_hessian_pattern(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_rod_hessian_pattern(((rod_ctx *)ctx)->rod, err), sparse_destroy_any);
}

static cs_status run_rod_problem_create(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_rod_problem_create(((rod_ctx *)ctx)->rod, err), problem_destroy_any);
}

/* The supports and loads of a cantilever with a pinned tip, on a problem made by setup. */
static cs_status rod_problem_fill(cs_rod_problem *p, cs_error *err)
{
    const bool mask[3] = {false, true, true};
    const double f[3] = {0, 0, -0.01}, g[3] = {0, 0, -9.81};
    cs_status st = cs_rod_problem_clamp(p, 0, err);
    if (st == CS_OK) st = cs_rod_problem_pin(p, 8, mask, err);
    if (st == CS_OK) st = cs_rod_problem_fix_theta(p, 7, err);
    if (st == CS_OK) st = cs_rod_problem_add_force(p, 6, f, err);
    if (st == CS_OK) st = cs_rod_problem_add_force(p, 7, f, err);
    if (st == CS_OK) st = cs_rod_problem_set_gravity(p, g, err);
    return st;
}

static void rod_problem_setup(void *ctx)
{
    rod_ctx *c = ctx;
    rod_setup(ctx);
    cs_error err;
    c->problem = cs_rod_problem_create(c->rod, &err);
    if (!c->problem) fail_msg("cs_rod_problem_create: %s", err.message);
}

static void filled_problem_setup(void *ctx)
{
    rod_problem_setup(ctx);
    cs_error err;
    if (rod_problem_fill(((rod_ctx *)ctx)->problem, &err) != CS_OK) fail_msg("rod problem: %s", err.message);
}

static cs_status run_rod_problem_setters(void *ctx, cs_error *err)
{
    return rod_problem_fill(((rod_ctx *)ctx)->problem, err);
}

/* Create a solver on the problem and solve from the rod's rest state. */
static cs_status run_newton(void *ctx, cs_error *err)
{
    rod_ctx *c = ctx;
    cs_model m = cs_rod_problem_model(c->problem);
    cs_newton_def def = cs_newton_def_default();
    def.max_iter = 30;
    cs_newton *s = cs_newton_create(&m, cs_rod_problem_fixed(c->problem), &def, err);
    if (!s) return err->status;
    double x[9 * 3 + 8];
    cs_rod_rest_state(c->rod, x);
    cs_newton_report rep;
    cs_status st = cs_newton_solve(s, x, &rep, err);
    double b[9 * 3 + 8], y[9 * 3 + 8];
    for (int i = 0; i < 9 * 3 + 8; ++i) b[i] = 1.0;
    if (st == CS_OK) st = cs_newton_solve_last(s, b, y, err);
    cs_newton_destroy(&s);
    return st;
}

/* Von Mises stress of a bent state. */
static cs_status run_rod_stress(void *ctx, cs_error *err)
{
    rod_ctx *c = ctx;
    double vmax;
    return cs_rod_von_mises(c->rod, c->x, c->mats, c->vm, &vmax, err);
}

static void oom_rod(void **state)
{
    (void)state;
    rod_ctx c;
    rod_ctx_init(&c);
    cs_section_def sd = cs_section_def_default();
    sd.mesh_size = 1;
    cs_error err;
    cs_section *sec = cs_section_create(&sd, &err);
    if (!sec) fail_msg("section: %s", err.message);
    for (int j = 0; j < 8; ++j) c.mats[j] = (cs_stress_material){sec, 2e9, 8e8};
    c.rod = cs_rod_create(&c.def, &err);
    if (!c.rod) fail_msg("rod: %s", err.message);
    cs_rod_rest_state(c.rod, c.x);
    for (int i = 0; i < 9; ++i) c.x[3 * i + 2] = 0.02 * i * i;
    if (cs_rod_set_state(c.rod, c.x, &err) != CS_OK) fail_msg("rod state: %s", err.message);
    oom_case stress = {"cs_rod_von_mises", NULL, run_rod_stress, NULL, NULL, 0, true};
    oom_loop(&stress, &c);
    cs_rod_destroy(&c.rod);
    cs_section_destroy(&sec);
    const oom_case cases[] = {
        {"cs_rod_create", NULL, run_rod_create, NULL, NULL, 0, false},
        {"cs_rod_clone", rod_setup, run_rod_clone, rod_teardown, NULL, 0, false},
        {"cs_rod_hessian_pattern", rod_setup, run_rod_hessian_pattern, rod_teardown, NULL, 0, false},
        {"cs_rod_problem_create", rod_setup, run_rod_problem_create, rod_teardown, NULL, 0, false},
        {"cs_rod_problem setters", rod_problem_setup, run_rod_problem_setters, rod_teardown, NULL, 0, true},
        {"cs_newton_create + solve (rod problem)", filled_problem_setup, run_newton, rod_teardown, NULL, 0, false},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
}

/* ---------------------------------------------------------------------------------- */
/* Sparse matrices and the CHOLMOD backend */

typedef struct sparse_ctx {
    int64_t rows[12], cols[12];
    cs_sparse *a;
    bool keep[8];
} sparse_ctx;

/* A tridiagonal 8 x 8 pattern (given in both triangles, with a duplicate), diagonally dominant. */
static void sparse_ctx_init(sparse_ctx *c)
{
    memset(c, 0, sizeof *c);
    for (int i = 0; i < 7; ++i) c->rows[i] = i + (i % 2), c->cols[i] = i + 1 - (i % 2);
    c->rows[7] = 3, c->cols[7] = 4;
    for (int i = 0; i < 8; ++i) c->keep[i] = i % 3 != 1;
}

static void sparse_setup(void *ctx)
{
    sparse_ctx *c = ctx;
    cs_error err;
    c->a = cs_sparse_create(8, 8, c->rows, c->cols, &err);
    if (!c->a) fail_msg("cs_sparse_create: %s", err.message);
    for (int i = 0; i < 8; ++i) {
        cs_sparse_add(c->a, i, i, 4.0);
        if (i + 1 < 8) cs_sparse_add(c->a, i, i + 1, -1.0);
    }
}

static void sparse_teardown(void *ctx) { cs_sparse_destroy(&((sparse_ctx *)ctx)->a); }

static cs_status run_sparse_create(void *ctx, cs_error *err)
{
    sparse_ctx *c = ctx;
    OOM_RETURN_OBJECT(cs_sparse_create(8, 8, c->rows, c->cols, err), sparse_destroy_any);
}

static cs_status run_sparse_clone(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_sparse_clone(((sparse_ctx *)ctx)->a, err), sparse_destroy_any);
}

static cs_status run_sparse_submatrix(void *ctx, cs_error *err)
{
    sparse_ctx *c = ctx;
    int64_t *map = NULL;
    cs_sparse *sub = cs_sparse_submatrix(c->a, c->keep, &map, err);
    if (!sub) {
        if (map) fail_msg("cs_sparse_submatrix failed but returned a map");
        return err->status;
    }
    cs_sparse_submatrix_update(c->a, map, sub);
    cs_free(map);
    cs_sparse_destroy(&sub);
    return CS_OK;
}

/* Create, analyze, factor (plain and diagonal shift), solve, for both factorization kinds. */
static cs_status run_cholesky(void *ctx, cs_error *err)
{
    sparse_ctx *c = ctx;
    cs_status st = CS_OK;
    for (int kind = 0; kind < 2 && st == CS_OK; ++kind) {
        cs_cholesky_def def = cs_cholesky_def_default();
        def.automatic = false, def.supernodal = kind == 1;
        cs_cholesky *ch = cs_cholesky_create(&def, err);
        if (!ch) return err->status;
        double b[8], d[8];
        for (int i = 0; i < 8; ++i) b[i] = 1.0 + i, d[i] = 1.0;
        st = cs_cholesky_analyze(ch, c->a, err);
        if (st == CS_OK) st = cs_cholesky_factor(ch, c->a, 0.0, err);
        if (st == CS_OK) st = cs_cholesky_solve(ch, b, b, err);
        if (st == CS_OK) st = cs_cholesky_factor_diag(ch, c->a, 0.5, d, err);
        if (st == CS_OK) st = cs_cholesky_solve(ch, b, b, err);
        cs_cholesky_destroy(&ch);
    }
    return st;
}

/* The eigen-solver on the 8 x 8 matrix: standard and with a diagonal mass, values and vectors. */
static cs_status run_eigen(void *ctx, cs_error *err)
{
    sparse_ctx *c = ctx;
    cs_eigen *e = cs_eigen_create(NULL, err);
    if (!e) return err->status;
    double vals[2], vecs[16], mass[8];
    for (int i = 0; i < 8; ++i) mass[i] = 1.0 + 0.1 * i;
    cs_status st = cs_eigen_lowest(e, c->a, NULL, 2, vals, vecs, NULL, err);
    if (st == CS_OK) st = cs_eigen_lowest(e, c->a, mass, 2, vals, NULL, NULL, err);
    cs_eigen_destroy(&e);
    return st;
}

static void oom_sparse(void **state)
{
    (void)state;
    sparse_ctx c;
    sparse_ctx_init(&c);
    const oom_case cases[] = {
        {"cs_sparse_create", NULL, run_sparse_create, NULL, NULL, 0, false},
        {"cs_sparse_clone", sparse_setup, run_sparse_clone, sparse_teardown, NULL, 0, false},
        {"cs_sparse_submatrix", sparse_setup, run_sparse_submatrix, sparse_teardown, NULL, 0, false},
        {"cs_cholesky_* (simplicial, supernodal)", sparse_setup, run_cholesky, sparse_teardown, NULL, 0, false},
        {"cs_eigen_create, cs_eigen_lowest", sparse_setup, run_eigen, sparse_teardown, NULL, 0, false},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
}

/* ---------------------------------------------------------------------------------- */
/* Sections */

static void section_destroy_any(void **p) { cs_section_destroy((cs_section **)p); }

static cs_status run_section(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_section_create(ctx, err), section_destroy_any);
}

static void oom_section(void **state)
{
    (void)state;
    /* a notched polygon (not convex: the mesher must recover a constrained edge) */
    static const double poly[] = {0, 0, 0.01, 0, 0.01, 0.004, 0.006, 0.004, 0.005, 0.002, 0.004, 0.004, 0, 0.004};
    cs_section_def defs[4];
    for (int k = 0; k < 4; ++k) defs[k] = cs_section_def_default(), defs[k].mesh_size = 0.5;
    defs[1].kind = CS_SECTION_ELLIPSE, defs[1].ellipse_segments = 12;
    defs[2].kind = CS_SECTION_L, defs[2].width = defs[2].height = 0.01, defs[2].thickness = 0.003;
    defs[3].kind = CS_SECTION_POLYGON, defs[3].polygon = poly, defs[3].polygon_count = 7;
    defs[3].mesh_size = 0.2; /* enough points to grow the mesher's arrays */
    const char *names[4] = {"cs_section_create (rectangle)", "cs_section_create (ellipse)",
                            "cs_section_create (L)", "cs_section_create (polygon)"};
    for (int k = 0; k < 4; ++k) {
        oom_case c = {names[k], NULL, run_section, NULL, NULL, 0, false};
        oom_loop(&c, &defs[k]);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Linkages: creation, deployment, the linkage format, OBJ import, the mesh export */

/* A 2 x 2 grid of joints (one cell), one rod with a free start, one curved rest segment; the
 * attraction gives deployed states an energy well above round-off. */
static const char linkage_text[] =
    "{\"format\": \"cshell.linkage/1\", \"name\": \"cell\","
    " \"materials\": {\"m\": {\"E\": 1e9, \"nu\": 0.3}},"
    " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.01, \"height\": 0.002, \"mesh_size\": 1}},"
    " \"material\": \"m\", \"section\": \"s\", \"edges_per_segment\": 5,"
    " \"joints\": [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], {\"position\": [0.1, 0.1, 0], \"normal\": [0, 0, 1]}],"
    " \"rods\": ["
    "  {\"joints\": [0, 1], \"start\": [-0.05, 0, 0], \"segments\": ["
    "    {\"points\": [[-0.05, 0, 0], [0, 0, 0]]}, {\"points\": [[0, 0, 0], [0.05, 0.004, 0], [0.1, 0, 0]]}]},"
    "  {\"joints\": [2, 3]}, {\"joints\": [0, 2]}, {\"joints\": [1, 3]}],"
    " \"actuation\": {\"joints\": [0, 1, 2, 3]}, \"pin_joint\": 0, \"attraction\": 1e-4,"
    " \"deployment\": {\"delta_deg\": 4, \"steps\": 2}}";

/* Two bent rods and three crossing ones, straight at rest, rest lengths solved, stacked by the
 * sections. */
static const char straight_text[] =
    "{\"format\": \"cshell.linkage/1\", \"materials\": {\"m\": {\"E\": 1e9, \"nu\": 0.3}},"
    " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.01, \"height\": 0.002, \"mesh_size\": 1}},"
    " \"material\": \"m\", \"section\": \"s\", \"edges_per_segment\": 5,"
    " \"joints\": [[0, 0, 0], [0.1, 0.01, 0], [0.2, 0, 0], [0, 0.1, 0], [0.1, 0.11, 0], [0.2, 0.1, 0]],"
    " \"rods\": [{\"joints\": [0, 1, 2], \"start\": [-0.05, 0, 0]}, {\"joints\": [3, 4, 5]}, {\"joints\": [0, 3]},"
    "   {\"joints\": [1, 4]}, {\"joints\": [2, 5]}],"
    " \"rest\": \"straight\", \"rest_length_solve\": true, \"stacking\": \"sections\"}";

/* Two rods crossing at one joint (an X), free ends, one curved segment. */
static const char x_text[] =
    "{\"format\": \"cshell.linkage/1\","
    " \"materials\": {\"m\": {\"E\": 1e9, \"nu\": 0.3}},"
    " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.01, \"height\": 0.002, \"mesh_size\": 1}},"
    " \"material\": \"m\", \"section\": \"s\", \"edges_per_segment\": 5, \"joints\": [[0, 0, 0]],"
    " \"rods\": [{\"joints\": [0], \"start\": [-0.1, 0, 0], \"end\": [0.1, 0, 0], \"segments\": ["
    "   {\"points\": [[-0.1, 0, 0], [-0.05, 0.004, 0], [0, 0, 0]]}, {\"points\": [[0, 0, 0], [0.1, 0, 0]]}]},"
    "  {\"joints\": [0], \"start\": [0, -0.1, 0], \"end\": [0, 0.1, 0]}]}";

/* The X as an OBJ line graph (the joint is vertex 1), and its cross-section file. */
static const char obj_text[] = "# X\nv 0 0 0\nv -0.1 0 0\nv 0.1 0 0\nv 0 -0.1 0\nv 0 0.1 0\nl 2 1\nl 1 3\nl 4 1 5\n";
/* A corner: two rods ending at one joint. */
static const char corner_obj_text[] = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nl 2 1 3\n";
static const char section_json_text[] =
    "{\"type\": \"Rectangle\", \"young\": 2000, \"poisson\": 0.3, \"params\": [0.002, 0.002]}";

typedef struct linkage_ctx {
    char dir[64], out[64]; /* inputs; outputs (emptied between runs) */
    char x_path[128], obj_path[128], corner_path[128], section_path[128];
    cs_linkage_file *file;  /* the grid, loaded */
    char *state_text;       /* the grid after a deployment, with its state */
    cs_linkage_file *state_file; /* that text, loaded */
    cs_linkage_file *straight; /* straight_text, loaded, with its linkage (rest lengths solved) */
    cs_linkage *straight_lk;
    char *straight_saved;   /* that linkage written: its rest lengths and stacking offsets given */
    cs_linkage *deployed;   /* the grid after the deployment, with stresses vm0 (read-only cases) */
    double *vm0;
    cs_linkage *lk;         /* made by setup, with q and scratch (nvars each; vm per rod vertex) */
    double *q, *g, *d, *dd, *vm;
    cs_sparse *h;
    cs_linkage_file *x_file; /* x_text, loaded */
    double *p, *gp, *gq, *L, *gL; /* scratch of the straight linkage's parameters */
    cs_deploy_def deploy;
} linkage_ctx;

static void linkage_file_destroy_any(void **p) { cs_linkage_file_destroy((cs_linkage_file **)p); }
static void linkage_destroy_any(void **p) { cs_linkage_destroy((cs_linkage **)p); }

static void write_input(const char *path, const char *text)
{
    cs_error err;
    if (cs_write_file_atomic(path, text, strlen(text), &err) != CS_OK) fail_msg("%s", err.message);
}

static void linkage_ctx_init(linkage_ctx *c)
{
    memset(c, 0, sizeof *c);
    oom_dir_make(c->dir, sizeof c->dir);
    oom_dir_make(c->out, sizeof c->out);
    snprintf(c->x_path, sizeof c->x_path, "%s/x.json", c->dir);
    snprintf(c->obj_path, sizeof c->obj_path, "%s/x.obj", c->dir);
    snprintf(c->corner_path, sizeof c->corner_path, "%s/corner.obj", c->dir);
    snprintf(c->section_path, sizeof c->section_path, "%s/section.json", c->dir);
    write_input(c->x_path, x_text);
    write_input(c->obj_path, obj_text);
    write_input(c->corner_path, corner_obj_text);
    write_input(c->section_path, section_json_text);
    cs_error err;
    c->file = cs_linkage_file_parse(linkage_text, "grid.json", &err);
    if (!c->file) fail_msg("linkage: %s", err.message);
    c->deploy = cs_deploy_def_default();
    c->deploy.delta_angle = 4 * CS_DEG;
    c->deploy.steps = 2;
    c->deploy.perturbation = 1e-3;
    cs_linkage *lk = cs_linkage_file_create(c->file, &err);
    if (!lk) fail_msg("linkage: %s", err.message);
    int64_t n = cs_linkage_nvars(lk), nv = cs_linkage_von_mises_count(lk);
    double *q = cs_malloc((size_t)n * sizeof *q);
    memcpy(q, cs_linkage_state(lk), (size_t)n * sizeof *q);
    cs_status st = cs_linkage_deploy(lk, q, &c->deploy, NULL, &err);
    if (st < 0) fail_msg("deploy: %s", err.message);
    c->vm0 = cs_malloc((size_t)nv * sizeof *c->vm0);
    if (cs_linkage_von_mises(lk, q, cs_linkage_file_stress(c->file), c->vm0, NULL, &err) != CS_OK)
        fail_msg("stress: %s", err.message);
    c->state_text = cs_linkage_file_json(c->file, lk, NULL, &err);
    if (!c->state_text) fail_msg("linkage json: %s", err.message);
    c->state_file = cs_linkage_file_parse(c->state_text, "deployed.json", &err);
    if (!c->state_file) fail_msg("linkage state: %s", err.message);
    cs_free(q);
    c->deployed = lk;
    c->x_file = cs_linkage_file_parse(x_text, "x.json", &err);
    if (!c->x_file) fail_msg("x: %s", err.message);
    c->straight = cs_linkage_file_parse(straight_text, "straight.json", &err);
    if (!c->straight) fail_msg("straight: %s", err.message);
    c->straight_lk = cs_linkage_file_create(c->straight, &err);
    if (!c->straight_lk) fail_msg("straight: %s", err.message);
    c->straight_saved = cs_linkage_file_json(c->straight, c->straight_lk, NULL, &err);
    if (!c->straight_saved) fail_msg("straight json: %s", err.message);
    size_t np = (size_t)cs_linkage_nparams(c->straight_lk), nq = (size_t)cs_linkage_nvars(c->straight_lk);
    size_t ns = (size_t)cs_linkage_nsegments(c->straight_lk);
    c->p = cs_malloc(np * sizeof(double)), c->gp = cs_malloc(np * sizeof(double));
    c->gq = cs_malloc(nq * sizeof(double)), c->L = cs_malloc(ns * sizeof(double)), c->gL = cs_malloc(ns * sizeof(double));
    cs_linkage_params_get(c->straight_lk, c->p);
}

static void linkage_ctx_free(linkage_ctx *c)
{
    cs_linkage_file_destroy(&c->file);
    cs_linkage_file_destroy(&c->state_file);
    cs_linkage_file_destroy(&c->x_file);
    cs_linkage_destroy(&c->straight_lk);
    cs_linkage_file_destroy(&c->straight);
    cs_free(c->straight_saved);
    cs_free(c->p), cs_free(c->gp), cs_free(c->gq), cs_free(c->L), cs_free(c->gL);
    cs_linkage_destroy(&c->deployed);
    cs_free(c->state_text), cs_free(c->vm0);
    oom_dir_remove(c->dir);
    oom_dir_remove(c->out);
}

static void linkage_setup(void *ctx)
{
    linkage_ctx *c = ctx;
    cs_error err;
    c->lk = cs_linkage_file_create(c->file, &err);
    if (!c->lk) fail_msg("linkage: %s", err.message);
    int64_t n = cs_linkage_nvars(c->lk), nv = cs_linkage_von_mises_count(c->lk);
    c->q = cs_malloc((size_t)n * sizeof *c->q);
    c->g = cs_calloc((size_t)n, sizeof *c->g), c->d = cs_calloc((size_t)n, sizeof *c->d);
    c->dd = cs_calloc((size_t)n, sizeof *c->dd), c->vm = cs_calloc((size_t)nv, sizeof *c->vm);
    memcpy(c->q, cs_linkage_state(c->lk), (size_t)n * sizeof *c->q);
    for (int64_t i = 0; i < n; ++i) c->d[i] = 1e-3 * (double)(i % 5);
    c->h = cs_linkage_hessian_pattern(c->lk, &err);
    if (!c->h) fail_msg("pattern: %s", err.message);
}

static void linkage_teardown(void *ctx)
{
    linkage_ctx *c = ctx;
    cs_free(c->q), cs_free(c->g), cs_free(c->d), cs_free(c->dd), cs_free(c->vm);
    c->q = c->g = c->d = c->dd = c->vm = NULL;
    cs_sparse_destroy(&c->h);
    cs_linkage_destroy(&c->lk);
}

static cs_status run_linkage_parse(void *ctx, cs_error *err)
{
    (void)ctx;
    OOM_RETURN_OBJECT(cs_linkage_file_parse(linkage_text, "grid.json", err), linkage_file_destroy_any);
}

static cs_status run_linkage_parse_state(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_file_parse(((linkage_ctx *)ctx)->state_text, "deployed.json", err),
                      linkage_file_destroy_any);
}

static cs_status run_linkage_load(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_file_load(((linkage_ctx *)ctx)->x_path, err), linkage_file_destroy_any);
}

static cs_status run_linkage_create(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_create(cs_linkage_file_def(((linkage_ctx *)ctx)->file), err), linkage_destroy_any);
}

static cs_status run_linkage_file_create(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_file_create(((linkage_ctx *)ctx)->file, err), linkage_destroy_any);
}

/* The linkage of a file with a saved state: built, then walked to the state. */
static cs_status run_linkage_restore(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_file_create(((linkage_ctx *)ctx)->state_file, err), linkage_destroy_any);
}

static cs_status run_straight_parse(void *ctx, cs_error *err)
{
    (void)ctx;
    OOM_RETURN_OBJECT(cs_linkage_file_parse(straight_text, "straight.json", err), linkage_file_destroy_any);
}

/* A saved straight linkage: rest lengths and stacking offsets read back. */
static cs_status run_straight_parse_saved(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_file_parse(((linkage_ctx *)ctx)->straight_saved, "saved.json", err),
                      linkage_file_destroy_any);
}

/* Built with the rest-length solve. */
static cs_status run_straight_create(void *ctx, cs_error *err)
{
    cs_rest_length_report rep;
    OOM_RETURN_OBJECT(cs_linkage_file_create_report(((linkage_ctx *)ctx)->straight, &rep, err), linkage_destroy_any);
}

static cs_status run_straight_json(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char *text = cs_linkage_file_json(c->straight, c->straight_lk, NULL, err);
    if (!text) return err->status;
    if (strcmp(text, c->straight_saved) != 0) fail_msg("cs_linkage_file_json: the text differs");
    cs_free(text);
    return CS_OK;
}

/* The model of the loaded X changed to straight and back (each validated by building the
 * linkage; a failed change leaves the file's next one the same work). */
static cs_status run_set_model(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    cs_linkage_model_def m = cs_linkage_file_model(c->x_file);
    m.rest = CS_LINKAGE_REST_STRAIGHT, m.stacking = CS_LINKAGE_STACK_NONE;
    cs_status st = cs_linkage_file_set_model(c->x_file, &m, err);
    m.rest = CS_LINKAGE_REST_FLAT, m.stacking = CS_LINKAGE_STACK_SECTIONS;
    if (st == CS_OK) st = cs_linkage_file_set_model(c->x_file, &m, err);
    return st;
}

/* Rest parameters and rest lengths of the straight linkage: gradients and products. */
static cs_status run_linkage_params(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    cs_linkage *lk = c->straight_lk;
    const double *q = cs_linkage_state(lk);
    cs_status st = cs_linkage_params_set(lk, c->p, err);
    if (st == CS_OK) st = cs_linkage_param_gradient(lk, q, c->gp, err);
    if (st == CS_OK) st = cs_linkage_mixed_jvp(lk, q, c->p, c->gq, err);
    if (st == CS_OK) st = cs_linkage_mixed_vjp(lk, q, c->gq, c->gp, err);
    if (st == CS_OK) st = cs_linkage_segment_rest_lengths(lk, c->L, err);
    if (st == CS_OK) st = cs_linkage_set_segment_rest_lengths(lk, c->L, err);
    if (st == CS_OK) st = cs_linkage_segment_length_gradient(lk, q, c->gL, err);
    return st;
}

static cs_status run_linkage_deploy(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    cs_deploy_step steps[2];
    cs_status st = cs_linkage_deploy(c->lk, c->q, &c->deploy, steps, err);
    return st == CS_NOT_POSDEF ? CS_OK : st;
}

/* Modes of the grid: the lumped mass and the lowest eigenpairs in the unit-mass metric. */
static cs_status run_linkage_modes(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    double vals[2];
    cs_status st = cs_linkage_lumped_mass(c->lk, false, c->g, err);
    if (st == CS_OK) st = cs_linkage_lowest_modes(c->lk, NULL, 2, vals, NULL, NULL, err);
    return st;
}

/* A deployment through a branch switch: the polar net of the deployment tests buckles at its fifth
 * step (eigen branching, both sides followed). */
typedef struct branch_ctx {
    cs_linkage *lk;
    double *q;
} branch_ctx;

static void branch_setup(void *ctx)
{
    branch_ctx *c = ctx;
    cs_test_net g = cs_test_polar_net();
    c->lk = cs_test_net_linkage(&g);
    c->q = cs_test_state_copy(c->lk);
}

static void branch_teardown(void *ctx)
{
    branch_ctx *c = ctx;
    cs_free(c->q);
    cs_linkage_destroy(&c->lk);
}

static cs_status run_branch_deploy(void *ctx, cs_error *err)
{
    branch_ctx *c = ctx;
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = 10, def.delta_angle = -0.4;
    cs_deploy_step steps[10];
    cs_status st = cs_linkage_deploy(c->lk, c->q, &def, steps, err);
    int branched = 0;
    for (int k = 0; k < 10 && st == CS_OK; ++k) branched += steps[k].branch != 0;
    if (st == CS_OK && branched != 1) fail_msg("the polar net deployed without its branch switch");
    return st;
}

static cs_status run_linkage_pattern(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_linkage_hessian_pattern(((linkage_ctx *)ctx)->lk, err), sparse_destroy_any);
}

/* The evaluations that allocate: Hessian, curvature of the path, torque, stress (the pattern made
 * by setup). */
static cs_status run_linkage_evaluations(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    cs_sparse *h = c->h;
    double tau, vmax;
    cs_status st = cs_linkage_set_state(c->lk, c->q, err);
    if (st == CS_OK) st = cs_linkage_gradient(c->lk, c->q, c->g, err);
    if (st == CS_OK) st = cs_linkage_hessian(c->lk, c->q, h, err);
    if (st == CS_OK) st = cs_linkage_gradient_curvature(c->lk, c->q, c->g, c->d, c->dd, err);
    if (st == CS_OK) st = cs_linkage_torque(c->lk, c->q, &tau, err);
    if (st == CS_OK) st = cs_linkage_set_attraction(c->lk, 1e-5, NULL, err);
    if (st == CS_OK)
        st = cs_linkage_von_mises(c->lk, c->q, cs_linkage_file_stress(c->file), c->vm, &vmax, err);
    return st;
}

static cs_status run_linkage_json(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char *text = cs_linkage_file_json(c->file, c->deployed, NULL, err);
    if (!text) return err->status;
    if (strcmp(text, c->state_text) != 0) fail_msg("cs_linkage_file_json: the text differs");
    cs_free(text);
    return CS_OK;
}

static cs_status run_linkage_write(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/out.json", c->out);
    cs_linkage_deployment dep = cs_linkage_file_deployment(c->file);
    dep.steps = 7;
    return cs_linkage_file_write(c->file, c->deployed, &dep, path, err);
}

static cs_status run_linkage_obj(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/mesh.obj", c->out);
    return cs_export_linkage_mesh(path, c->deployed, NULL, cs_linkage_file_section(c->file), NULL, err);
}

static cs_status run_linkage_ply(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/mesh.ply", c->out);
    return cs_export_linkage_mesh(path, c->deployed, cs_linkage_state(c->deployed), cs_linkage_file_section(c->file),
                                  c->vm0, err);
}

/* All four deployed-state exports (beams, OBJ, DXF, glTF, joints.csv). */
static cs_status run_deployed_export(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char p[4][128];
    const char *names[4] = {"dep.obj", "dep.dxf", "dep.glb", "joints.csv"};
    for (int k = 0; k < 4; ++k) snprintf(p[k], sizeof p[k], "%s/%s", c->out, names[k]);
    return cs_deployed_export(c->deployed, cs_linkage_file_section(c->file), c->vm0, p[0], p[1], p[2], p[3], err);
}

/* The linkage picture with tubes and the three-view sheet. */
static cs_status run_linkage_picture(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/picture.png", c->out);
    cs_linkage_picture_def d = cs_linkage_picture_def_default();
    d.section = cs_linkage_file_section(c->file), d.views = 3;
    return cs_linkage_picture_png(path, c->deployed, c->vm0, &d, err);
}

static cs_linkage_obj_def obj_def(void)
{
    cs_linkage_obj_def def = cs_linkage_obj_def_default();
    def.props = (cs_rod_edge_props){1e3, {1e-2, 0, 2e-2}, 5e-3, 0};
    def.edges_per_segment = 5;
    return def;
}

static cs_status run_obj_text(void *ctx, cs_error *err)
{
    (void)ctx;
    cs_linkage_obj_def def = obj_def();
    cs_linkage_obj obj;
    cs_status st = cs_linkage_def_from_obj_text(obj_text, "x.obj", &def, &obj, err);
    cs_linkage_obj_free(&obj);
    return st;
}

static cs_status run_obj_file(void *ctx, cs_error *err)
{
    cs_linkage_obj_def def = obj_def();
    cs_linkage_obj obj;
    cs_status st = cs_linkage_def_from_obj(((linkage_ctx *)ctx)->obj_path, &def, &obj, err);
    cs_linkage_obj_free(&obj);
    return st;
}

static cs_status run_linkage_from_obj(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    OOM_RETURN_OBJECT(cs_linkage_file_from_obj(c->corner_path, c->section_path, err), linkage_file_destroy_any);
}

static cs_status run_section_json(void *ctx, cs_error *err)
{
    linkage_ctx *c = ctx;
    cs_section_json sj;
    cs_status st = cs_section_json_parse(section_json_text, "section.json", &sj, err);
    if (st == CS_OK) st = cs_section_json_load(c->section_path, &sj, err);
    return st;
}

static void oom_linkage(void **state)
{
    (void)state;
    linkage_ctx c;
    linkage_ctx_init(&c);
    const oom_case cases[] = {
        {"cs_linkage_create (2 x 2 joints)", NULL, run_linkage_create, NULL, NULL, 0, false},
        {"cs_linkage_deploy (2 steps)", linkage_setup, run_linkage_deploy, linkage_teardown, NULL, 0, true},
        {"cs_linkage_hessian_pattern", linkage_setup, run_linkage_pattern, linkage_teardown, NULL, 0, false},
        {"cs_linkage_lumped_mass, cs_linkage_lowest_modes", linkage_setup, run_linkage_modes, linkage_teardown, NULL, 0,
         true},
        {"linkage evaluations", linkage_setup, run_linkage_evaluations, linkage_teardown, NULL, 0, true},
        {"cs_linkage_file_parse", NULL, run_linkage_parse, NULL, NULL, 0, false},
        {"cs_linkage_file_parse (saved state)", NULL, run_linkage_parse_state, NULL, NULL, 0, false},
        {"cs_linkage_file_load (X)", NULL, run_linkage_load, NULL, NULL, 0, false},
        {"cs_linkage_file_create", NULL, run_linkage_file_create, NULL, NULL, 0, false},
        {"cs_linkage_file_create (state restore)", NULL, run_linkage_restore, NULL, NULL, 0, false},
        {"cs_linkage_file_json", NULL, run_linkage_json, NULL, NULL, 0, false},
        {"cs_linkage_file_write", NULL, run_linkage_write, NULL, c.out, 0, true},
        {"cs_export_linkage_mesh (OBJ)", NULL, run_linkage_obj, NULL, c.out, 0, true},
        {"cs_export_linkage_mesh (PLY, stress)", NULL, run_linkage_ply, NULL, c.out, 0, true},
        {"cs_deployed_export", NULL, run_deployed_export, NULL, c.out, 0, true},
        {"cs_linkage_picture_png (tubes, 3 views)", NULL, run_linkage_picture, NULL, c.out, 0, true},
        {"cs_linkage_def_from_obj_text (X)", NULL, run_obj_text, NULL, NULL, 0, true},
        {"cs_linkage_def_from_obj (X)", NULL, run_obj_file, NULL, NULL, 0, true},
        {"cs_linkage_file_from_obj (corner)", NULL, run_linkage_from_obj, NULL, NULL, 0, false},
        {"cs_section_json_parse + load", NULL, run_section_json, NULL, NULL, 0, true},
        {"cs_linkage_file_parse (straight, stacked)", NULL, run_straight_parse, NULL, NULL, 0, false},
        {"cs_linkage_file_parse (rest lengths, offsets)", NULL, run_straight_parse_saved, NULL, NULL, 0, false},
        {"cs_linkage_file_create_report (rest lengths)", NULL, run_straight_create, NULL, NULL, 0, false},
        {"cs_linkage_file_json (straight)", NULL, run_straight_json, NULL, NULL, 0, false},
        {"cs_linkage_file_set_model (X)", NULL, run_set_model, NULL, NULL, 0, true},
        {"linkage rest parameters and lengths", NULL, run_linkage_params, NULL, NULL, 0, true},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
    linkage_ctx_free(&c);
    branch_ctx b = {NULL, NULL};
    const oom_case branch = {"cs_linkage_deploy (branch switch)", branch_setup, run_branch_deploy, branch_teardown,
                             NULL, 0, true};
    oom_loop(&branch, &b);
}

/* ---------------------------------------------------------------------------------- */
/* Scenarios: reader, solve, result file, pictures */

/* Two rods: a cantilever under a tip load and its weight; a twisted, curved rod of two sections
 * with pins and a displacement. */
static const char scenario_text[] =
    "{\"format\": \"cshell.scenario/1\", \"name\": \"two rods\", \"gravity\": [0, 0, -9.81],"
    " \"materials\": {\"steel\": {\"E\": 2.1e11, \"nu\": 0.3, \"density\": 7850},"
    "   \"gfrp\": {\"E\": 2.6e10, \"G\": 4e9, \"density\": 1900}},"
    " \"sections\": {\"strip\": {\"type\": \"rectangle\", \"width\": 0.02, \"height\": 0.002, \"mesh_size\": 1},"
    "   \"tee\": {\"type\": \"polygon\", \"points\": [[0, 0], [0.01, 0], [0.01, 0.002], [0.006, 0.002],"
    "     [0.006, 0.008], [0.004, 0.008], [0.004, 0.002], [0, 0.002]], \"mesh_size\": 1}},"
    " \"solver\": {\"max_iterations\": 50},"
    " \"rods\": [{\"name\": \"cantilever\", \"line\": {\"from\": [0, 0, 0], \"to\": [0.5, 0, 0], \"edges\": 5},"
    "   \"material\": \"steel\", \"section\": \"strip\", \"d2\": [0, 0, 1],"
    "   \"supports\": [{\"type\": \"clamp\", \"end\": \"start\"}],"
    "   \"loads\": [{\"type\": \"force\", \"vertex\": 5, \"value\": [0, 0, -0.5]}]},"
    "  {\"name\": \"arch\", \"arc\": {\"center\": [0, 0, 0], \"radius\": 0.3, \"start_deg\": 0, \"end_deg\": 90,"
    "   \"edges\": 4}, \"material\": \"gfrp\", \"edge_sections\": [\"strip\", \"tee\", \"tee\", \"strip\"],"
    "   \"rest_twist\": [0.01, 0, -0.01], \"initial\": {\"theta\": [0, 0.01, 0.02, 0.03]},"
    "   \"supports\": [{\"type\": \"twist\", \"end\": \"start\", \"angle_deg\": 5},"
    "     {\"type\": \"pin\", \"vertex\": 4, \"components\": \"xz\"},"
    "     {\"type\": \"displacement\", \"vertex\": 3, \"value\": [0, 0, 0.001]}]}]}";

/* One rod, no name (the file name is used). */
static const char small_scenario_text[] =
    "{\"format\": \"cshell.scenario/1\", \"materials\": {\"m\": {\"E\": 1e9, \"nu\": 0.3}},"
    " \"sections\": {\"s\": {\"type\": \"ellipse\", \"width\": 0.01, \"height\": 0.004, \"mesh_size\": 1}},"
    " \"rods\": [{\"name\": \"r\", \"points\": [[0, 0, 0], [0.1, 0, 0], [0.2, 0.01, 0]], \"material\": \"m\","
    "   \"section\": \"s\", \"initial\": {\"points\": [[0, 0, 0], [0.1, 0, 0.001], [0.2, 0.01, 0]]}}]}";

typedef struct scenario_ctx {
    char dir[64], out[64], path[128];
    cs_scenario *scenario;     /* loaded once */
    cs_scenario_result *result; /* solved once */
    char *result_text;
} scenario_ctx;

static void scenario_destroy_any(void **p) { cs_scenario_destroy((cs_scenario **)p); }
static void result_destroy_any(void **p) { cs_scenario_result_destroy((cs_scenario_result **)p); }

static cs_status run_scenario_parse(void *ctx, cs_error *err)
{
    (void)ctx;
    OOM_RETURN_OBJECT(cs_scenario_parse(scenario_text, "two.json", err), scenario_destroy_any);
}

static cs_status run_scenario_load(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_scenario_load(((scenario_ctx *)ctx)->path, err), scenario_destroy_any);
}

static cs_status run_scenario_solve(void *ctx, cs_error *err)
{
    cs_scenario_solve_def def = cs_scenario_solve_def_default();
    OOM_RETURN_OBJECT(cs_scenario_solve(cs_scenario_definition(((scenario_ctx *)ctx)->scenario), &def, err),
                      result_destroy_any);
}

static cs_status run_result_json(void *ctx, cs_error *err)
{
    scenario_ctx *c = ctx;
    char *text = cs_scenario_result_json(c->result, err);
    if (!text) return err->status;
    if (strcmp(text, c->result_text) != 0) fail_msg("cs_scenario_result_json: the text differs");
    cs_free(text);
    return CS_OK;
}

static cs_status run_result_write(void *ctx, cs_error *err)
{
    scenario_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/result.json", c->out);
    return cs_scenario_result_write(c->result, path, err);
}

static cs_status run_scenario_picture(void *ctx, cs_error *err)
{
    scenario_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/picture.png", c->out);
    cs_render_def def = cs_render_def_default();
    def.width = 160, def.height = 120;
    return cs_scenario_picture_png(cs_scenario_definition(c->scenario), c->result, path, &def, err);
}

/* A scene with every kind of element: coloured and plain polylines, labels, markers. */
static cs_status run_render_png(void *ctx, cs_error *err)
{
    scenario_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/scene.png", c->out);
    static const double pts[] = {0, 0, 0, 1, 0, 0, 1, 1, 0.5, 0, 1, 1};
    static const double vals[] = {0, 1e6, 2e6, 3e6};
    cs_render_polyline lines[3] = {
        {4, pts, vals, {0, 0, 0}, 2, "stress", 0.05},
        {3, pts, NULL, {0.5, 0.5, 0.5}, 0, "rest", 0},
        {2, pts + 6, NULL, {1, 0, 0}, 1, NULL, 0},
    };
    cs_render_marker marks[CS_RENDER_MARKER_KINDS];
    for (int k = 0; k < CS_RENDER_MARKER_KINDS; ++k)
        marks[k] = (cs_render_marker){(cs_render_marker_kind)k, {pts[3 * (k % 4)], pts[3 * (k % 4) + 1], 0}, {0, 0, -1}, k == CS_RENDER_MARKER_POINT ? "point" : NULL};
    cs_render_scene scene = {"title", "subtitle", 3, lines, CS_RENDER_MARKER_KINDS, marks, "stress (MPa)", 1e6, 0, 0,
                             true};
    cs_render_def def = cs_render_def_default();
    def.width = 160, def.height = 120;
    return cs_render_polylines_png(path, &scene, &def, err);
}

/* A chart with a log axis, a gap, a labelled and an automatically coloured series. */
static cs_status run_plot_png(void *ctx, cs_error *err)
{
    scenario_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/plot.png", c->out);
    static const double x[4] = {0, 1, 2, 3}, y[4] = {1, 0.1, NAN, 0.002};
    cs_plot_series s[2] = {{"J", 4, x, y, {0, 0, 1}, false}, {NULL, 4, x, x, {-1, -1, -1}, false}};
    cs_plot_def def = cs_plot_def_default();
    def.width = 160, def.height = 120, def.title = "title", def.xlabel = "x", def.ylabel = "y", def.log_y = true;
    return cs_plot_png(path, s, 2, &def, err);
}

static void oom_scenario(void **state)
{
    (void)state;
    scenario_ctx c;
    memset(&c, 0, sizeof c);
    oom_dir_make(c.dir, sizeof c.dir);
    oom_dir_make(c.out, sizeof c.out);
    snprintf(c.path, sizeof c.path, "%s/small.json", c.dir);
    write_input(c.path, small_scenario_text);
    cs_error err;
    c.scenario = cs_scenario_parse(scenario_text, "two.json", &err);
    if (!c.scenario) fail_msg("scenario: %s", err.message);
    cs_scenario_solve_def sd = cs_scenario_solve_def_default();
    c.result = cs_scenario_solve(cs_scenario_definition(c.scenario), &sd, &err);
    if (!c.result) fail_msg("solve: %s", err.message);
    if (cs_scenario_result_status(c.result) != CS_OK) fail_msg("solve: not converged");
    c.result_text = cs_scenario_result_json(c.result, &err);
    if (!c.result_text) fail_msg("result: %s", err.message);
    const oom_case cases[] = {
        {"cs_scenario_parse", NULL, run_scenario_parse, NULL, NULL, 0, false},
        {"cs_scenario_load (one rod)", NULL, run_scenario_load, NULL, NULL, 0, false},
        {"cs_scenario_solve", NULL, run_scenario_solve, NULL, NULL, 0, false},
        {"cs_scenario_result_json", NULL, run_result_json, NULL, NULL, 0, false},
        {"cs_scenario_result_write", NULL, run_result_write, NULL, c.out, 0, true},
        {"cs_scenario_picture_png", NULL, run_scenario_picture, NULL, c.out, 0, true},
        {"cs_render_polylines_png", NULL, run_render_png, NULL, c.out, 0, true},
        {"cs_plot_png", NULL, run_plot_png, NULL, c.out, 0, true},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
    cs_free(c.result_text);
    cs_scenario_result_destroy(&c.result);
    cs_scenario_destroy(&c.scenario);
    oom_dir_remove(c.dir);
    oom_dir_remove(c.out);
}

/* ---------------------------------------------------------------------------------- */
/* Designs: the design format, the design map, the cut layout */

/* Two curves crossing at node 0 (an X), free ends 1..4, k = 1. */
static const char design_text[] =
    "{\"format\": \"cshell.design/1\", \"name\": \"cross\", \"description\": \"two curves\","
    " \"materials\": {\"m\": {\"E\": 3e9, \"nu\": 0.35}},"
    " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.008, \"height\": 0.002, \"mesh_size\": 1}},"
    " \"material\": \"m\", \"section\": \"s\", \"control_points\": 1, \"edges_per_segment\": 5,"
    " \"nodes\": [[0, 0], [-0.1, 0], [0.1, 0], [0, -0.1], [0, 0.1]], \"curves\": [[1, 0, 2], [3, 0, 4]],"
    " \"offsets\": [[0.005], [-0.004], [0], [0.003]],"
    " \"actuation\": {\"nodes\": [0]}, \"pin_node\": 0, \"deployment\": {\"angle_deg\": 80, \"steps\": 2}}";

/* The smallest design: two curves ending at one joint (k = 0). */
static const char corner_design_text[] =
    "{\"format\": \"cshell.design/1\", \"materials\": {\"m\": {\"E\": 3e9, \"nu\": 0.35}},"
    " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.008, \"height\": 0.002, \"mesh_size\": 1}},"
    " \"material\": \"m\", \"section\": \"s\", \"control_points\": 0, \"edges_per_segment\": 5,"
    " \"nodes\": [[0, 0], [0.1, 0], [0, 0.1]], \"curves\": [[1, 0], [2, 0]]}";

/* A closed ring through nodes 0, 1, 2 (r = 50 mm) crossed by three radial curves with free ends. */
static const char ring_design_text[] =
    "{\"format\": \"cshell.design/1\", \"materials\": {\"m\": {\"E\": 3e9, \"nu\": 0.35}},"
    " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.008, \"height\": 0.002, \"mesh_size\": 1}},"
    " \"material\": \"m\", \"section\": \"s\", \"control_points\": 0, \"edges_per_segment\": 5,"
    " \"nodes\": [[0.05, 0], [-0.025, 0.0433], [-0.025, -0.0433], [0.03, 0], [-0.015, 0.026], [-0.015, -0.026],"
    " [0.07, 0], [-0.035, 0.0606], [-0.035, -0.0606]], \"curves\": [[0, 1, 2, 0], [3, 0, 6], [4, 1, 7], [5, 2, 8]]}";

typedef struct design_ctx {
    char dir[64], out[64], corner_path[128], x_path[128];
    cs_design_file *file, *ring; /* design_text, ring_design_text */
    double *P, *dP, *gq, *r, *dr; /* scratch: samples, rest parameters and their products */
    cs_cut_layout cut, ring_cut;
    cs_design_write_def wdef;
    cs_lattice_def lattice;
    cs_layout layout, edited; /* a lattice; a copy made by setup for the edits */
    cs_design *design;        /* the lattice's design, made by setup */
    cs_layout_edit edit;
    const char *spec; /* an edit of the edit language */
    cs_rbf_point rbf[2];
    int64_t remove[2];
} design_ctx;

static void design_file_destroy_any(void **p) { cs_design_file_destroy((cs_design_file **)p); }
static void design_destroy_any(void **p) { cs_design_destroy((cs_design **)p); }
static void symmetry_destroy_any(void **p) { cs_design_symmetry_destroy((cs_design_symmetry **)p); }

static cs_cut_source cut_source(const cs_design_file *f)
{
    return (cs_cut_source){cs_design_file_def(f), cs_design_file_q(f), cs_design_file_families(f),
                           cs_design_file_beam_width(f)};
}

static cs_status run_design_parse(void *ctx, cs_error *err)
{
    (void)ctx;
    OOM_RETURN_OBJECT(cs_design_file_parse(design_text, "cross.json", err), design_file_destroy_any);
}

static cs_status run_design_load(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_design_file_load(((design_ctx *)ctx)->corner_path, err), design_file_destroy_any);
}

static cs_status run_design_create(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_design_create(cs_design_file_def(((design_ctx *)ctx)->file), err), design_destroy_any);
}

/* Sampling, the rest map and their derivatives (scratch of the file's design). */
static cs_status run_design_maps(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    cs_design *d = cs_design_file_design(c->file);
    const double *q = cs_design_file_q(c->file);
    int64_t nr = cs_design_rest_nparams(d, 5);
    double dev;
    cs_status st = cs_design_sample(d, q, c->P, &dev, err);
    if (st == CS_OK) st = cs_design_jvp(d, q, q, c->dP, err);
    if (st == CS_OK) st = cs_design_vjp(d, q, c->P, c->gq, err);
    if (st == CS_OK) st = cs_design_rest_params(d, q, nr, c->r, err);
    if (st == CS_OK) st = cs_design_rest_jvp(d, q, q, nr, c->dr, err);
    if (st == CS_OK) st = cs_design_rest_vjp(d, q, c->r, nr, c->gq, err);
    return st;
}

static cs_status run_design_to_linkage(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    cs_design_linkage dl;
    cs_rod_edge_props props = cs_design_file_props(c->file);
    cs_status st = cs_design_to_linkage_def(cs_design_file_design(c->file), cs_design_file_q(c->file), &props, &dl, err);
    cs_design_linkage_free(&dl);
    return st;
}

static cs_status run_design_file_linkage(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_design_file_linkage(((design_ctx *)ctx)->file, err), linkage_file_destroy_any);
}

static cs_status run_design_or_linkage_design(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_design_or_linkage_load(((design_ctx *)ctx)->corner_path, err), linkage_file_destroy_any);
}

static cs_status run_design_or_linkage_linkage(void *ctx, cs_error *err)
{
    OOM_RETURN_OBJECT(cs_design_or_linkage_load(((design_ctx *)ctx)->x_path, err), linkage_file_destroy_any);
}

static cs_status run_design_symmetry(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    const cs_design *d = cs_design_file_design(c->file);
    int64_t nn = cs_design_nnodes(d), no = cs_design_nvars(d) - 2 * nn, base[64], copy[64], ob[64];
    for (int64_t i = 0; i < nn; ++i) base[i] = i, copy[i] = 0;
    for (int64_t i = 0; i < no; ++i) ob[i] = i;
    cs_design_symmetry_def sd = cs_design_symmetry_def_default();
    sd.nbase_nodes = nn, sd.nbase_offsets = no, sd.node_base = base, sd.node_copy = copy, sd.offset_base = ob;
    OOM_RETURN_OBJECT(cs_design_symmetry_create(d, &sd, err), symmetry_destroy_any);
}

/* The status of a formatter's text (freed). */
static cs_status text_status(char *text, cs_error *err)
{
    if (!text) return err->status;
    cs_free(text);
    return CS_OK;
}

static cs_status run_design_text(void *ctx, cs_error *err)
{
    return text_status(cs_design_file_format_text(&((design_ctx *)ctx)->wdef, err), err);
}

static cs_status run_design_write(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/design.json", c->out);
    return cs_design_file_write(&c->wdef, path, err);
}

/* The loaded design written back with its own variables (the text parsed back inside). */
static cs_status run_design_format_q(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    return text_status(cs_design_file_format_q(c->file, cs_design_file_q(c->file), err), err);
}

static cs_status run_design_write_q(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/design_q.json", c->out);
    return cs_design_file_write_q(c->file, cs_design_file_q(c->file), path, err);
}

/* The cut layout of f (2 mm steps, widened by 2 mm): round ends with holes, then (both) square ends
 * without; a closed ring (ring) must have its inner loop. */
static cs_status cut_build(const cs_design_file *f, bool ring, bool both, cs_error *err)
{
    cs_cut_source src = cut_source(f);
    cs_cut_def def = cs_cut_def_default();
    def.max_step = 2, def.widen = 2;
    cs_status st = CS_OK;
    for (int pass = 0; pass < (both ? 2 : 1) && st == CS_OK; ++pass) {
        if (pass) def.square_ends = true, def.hole_diameter = 0;
        cs_cut_layout l;
        st = cs_cut_build(&src, &def, &l, err);
        if (st == CS_OK && ring && l.beams[0].ninner == 0) st = cs_error_set(err, CS_ERR_INVALID, "the ring has no inner loop");
        cs_cut_free(&l);
    }
    return st;
}

static cs_status run_cut_build(void *ctx, cs_error *err) { return cut_build(((design_ctx *)ctx)->file, false, true, err); }
/* A closed ring's two loops. */
static cs_status run_cut_ring(void *ctx, cs_error *err) { return cut_build(((design_ctx *)ctx)->ring, true, false, err); }

/* The ring's cut files (c->ring_cut): SVG (svg), else DXF. */
static cs_status run_cut_ring_file(design_ctx *c, bool svg, cs_error *err)
{
    char path[128];
    snprintf(path, sizeof path, "%s/ring.%s", c->out, svg ? "svg" : "dxf");
    return svg ? cs_cut_write_svg(&c->ring_cut, path, err) : cs_cut_write_dxf(&c->ring_cut, path, err);
}

static cs_status run_cut_ring_svg(void *ctx, cs_error *err) { return run_cut_ring_file(ctx, true, err); }
static cs_status run_cut_ring_dxf(void *ctx, cs_error *err) { return run_cut_ring_file(ctx, false, err); }

static cs_status run_cut_svg(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/cut.svg", c->out);
    return cs_cut_write_svg(&c->cut, path, err);
}

static cs_status run_cut_dxf(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/cut.dxf", c->out);
    return cs_cut_write_dxf(&c->cut, path, err);
}

static cs_status run_cut_csv(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/beams.csv", c->out);
    return cs_cut_write_csv(&c->cut, path, err);
}

static void oom_design(void **state)
{
    (void)state;
    design_ctx c;
    memset(&c, 0, sizeof c);
    oom_dir_make(c.dir, sizeof c.dir);
    oom_dir_make(c.out, sizeof c.out);
    snprintf(c.x_path, sizeof c.x_path, "%s/x.json", c.dir);
    snprintf(c.corner_path, sizeof c.corner_path, "%s/corner.json", c.dir);
    write_input(c.corner_path, corner_design_text);
    write_input(c.x_path, x_text);
    cs_error err;
    c.file = cs_design_file_parse(design_text, "cross.json", &err);
    if (!c.file) fail_msg("design: %s", err.message);
    c.ring = cs_design_file_parse(ring_design_text, "ring.json", &err);
    if (!c.ring) fail_msg("ring design: %s", err.message);
    const cs_design *d = cs_design_file_design(c.file);
    size_t nq = (size_t)cs_design_nvars(d), nP = (size_t)cs_design_nsamples(d), nr = (size_t)cs_design_rest_nparams(d, 5);
    c.P = cs_malloc(nP * sizeof(double)), c.dP = cs_malloc(nP * sizeof(double)), c.gq = cs_malloc(nq * sizeof(double));
    c.r = cs_malloc(nr * sizeof(double)), c.dr = cs_malloc(nr * sizeof(double));
    cs_cut_source src = cut_source(c.file);
    cs_cut_def cd = cs_cut_def_default();
    cd.max_step = 2;
    if (cs_cut_build(&src, &cd, &c.cut, &err) != CS_OK) fail_msg("cut: %s", err.message);
    cs_cut_source ring_src = cut_source(c.ring);
    if (cs_cut_build(&ring_src, &cd, &c.ring_cut, &err) != CS_OK) fail_msg("ring cut: %s", err.message);
    const cs_design_def *dd = cs_design_file_def(c.file);
    static const int64_t actuated[1] = {0};
    c.wdef = cs_design_write_def_default();
    c.wdef.name = "cross", c.wdef.description = "two \"curves\"";
    c.wdef.width = c.wdef.height = 0.002; /* a square section: a small mesh at the default size */
    c.wdef.control_points = 1, c.wdef.edges_per_segment = 5;
    c.wdef.nnodes = dd->nnodes, c.wdef.xy = cs_design_file_q(c.file);
    c.wdef.ncurves = dd->ncurves, c.wdef.curves = dd->curves;
    c.wdef.offsets = cs_design_file_q(c.file) + 2 * dd->nnodes;
    c.wdef.nactuated = 1, c.wdef.actuated = actuated, c.wdef.pin_node = 0;
    c.wdef.deploy_angle_deg = 80, c.wdef.deploy_steps = 2, c.wdef.deploy_perturbation = 1e-3;
    const oom_case cases[] = {
        {"cs_design_file_parse", NULL, run_design_parse, NULL, NULL, 0, false},
        {"cs_design_file_load (corner)", NULL, run_design_load, NULL, NULL, 0, false},
        {"cs_design_create", NULL, run_design_create, NULL, NULL, 0, false},
        {"design sampling and rest map", NULL, run_design_maps, NULL, NULL, 0, true},
        {"cs_design_to_linkage_def", NULL, run_design_to_linkage, NULL, NULL, 0, true},
        {"cs_design_file_linkage", NULL, run_design_file_linkage, NULL, NULL, 0, false},
        {"cs_design_or_linkage_load (corner design)", NULL, run_design_or_linkage_design, NULL, NULL, 0, false},
        {"cs_design_or_linkage_load (X linkage)", NULL, run_design_or_linkage_linkage, NULL, NULL, 0, false},
        /* its sections have the default mesh (8 ms each): the parse between is looped over above */
        {"cs_design_file_write", NULL, run_design_write, NULL, c.out, 4, true},
        {"cs_design_symmetry_create", NULL, run_design_symmetry, NULL, NULL, 0, false},
        {"cs_design_file_format_text", NULL, run_design_text, NULL, NULL, 0, false},
        {"cs_design_file_format_q", NULL, run_design_format_q, NULL, NULL, 0, false},
        {"cs_design_file_write_q", NULL, run_design_write_q, NULL, c.out, 4, true},
        {"cs_cut_build (round, square ends)", NULL, run_cut_build, NULL, NULL, 0, true},
        {"cs_cut_build (a closed ring)", NULL, run_cut_ring, NULL, NULL, 0, true},
        {"cs_cut_write_svg (a closed ring)", NULL, run_cut_ring_svg, NULL, c.out, 0, true},
        {"cs_cut_write_dxf (a closed ring)", NULL, run_cut_ring_dxf, NULL, c.out, 0, true},
        {"cs_cut_write_svg", NULL, run_cut_svg, NULL, c.out, 0, true},
        {"cs_cut_write_dxf", NULL, run_cut_dxf, NULL, c.out, 0, true},
        {"cs_cut_write_csv", NULL, run_cut_csv, NULL, c.out, 0, true},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
    cs_cut_free(&c.cut), cs_cut_free(&c.ring_cut);
    cs_free(c.P), cs_free(c.dP), cs_free(c.gq), cs_free(c.r), cs_free(c.dr);
    cs_design_file_destroy(&c.file), cs_design_file_destroy(&c.ring);
    oom_dir_remove(c.dir);
    oom_dir_remove(c.out);
}

/* ---------------------------------------------------------------------------------- */
/* Design families and edits */

static cs_status run_family_lattices(void *ctx, cs_error *err)
{
    (void)ctx;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = 4, ld.ny = 3, ld.rotation = 0.1;
    cs_layout L;
    cs_status st = cs_layout_lattice(&ld, &L, err);
    cs_layout_free(&L);
    if (st != CS_OK) return st;
    ld.rhombic = true, ld.nx = 5, ld.control_points = 2;
    st = cs_layout_lattice(&ld, &L, err);
    cs_layout_free(&L);
    return st;
}

static cs_status run_family_annuli(void *ctx, cs_error *err)
{
    (void)ctx;
    cs_annulus_def ad = cs_annulus_def_default();
    ad.nangular = 6, ad.nrings = 3;
    cs_layout L;
    cs_status st = cs_layout_annulus(&ad, &L, err);
    cs_layout_free(&L);
    if (st != CS_OK) return st;
    ad.seam_stub = 0;
    st = cs_layout_annulus(&ad, &L, err);
    cs_layout_free(&L);
    if (st != CS_OK) return st;
    ad.rhombic = true;
    st = cs_layout_annulus(&ad, &L, err);
    cs_layout_free(&L);
    return st;
}

static cs_status run_family_ring(void *ctx, cs_error *err)
{
    (void)ctx;
    cs_ring_def rd = cs_ring_def_default();
    rd.ncopies = 4;
    cs_layout L;
    cs_status st = cs_layout_ring(&rd, &L, err);
    cs_layout_free(&L);
    return st;
}

static cs_status run_family_polar(void *ctx, cs_error *err)
{
    (void)ctx;
    cs_polar_edit E[3];
    memset(E, 0, sizeof E);
    E[0].kind = CS_POLAR_RBF, E[0].theta = 0.15, E[0].rho = 1.3, E[0].strength = -0.1, E[0].extent = 0.8;
    E[1].kind = CS_POLAR_TWIST, E[1].tau = 0.4;
    E[2].kind = CS_POLAR_PROFILE, E[2].power = 1.5;
    cs_annulus_def ad = cs_annulus_def_default();
    ad.nangular = 6, ad.nrings = 3, ad.control_points = 2;
    cs_layout L;
    cs_status st = cs_layout_annulus_polar(&ad, 3, E, &L, err);
    cs_layout_free(&L);
    return st;
}

static cs_status run_layout_copy(void *ctx, cs_error *err)
{
    cs_layout L;
    cs_status st = cs_layout_copy(&((design_ctx *)ctx)->layout, &L, err);
    cs_layout_free(&L);
    return st;
}

static void edit_setup(void *ctx)
{
    design_ctx *c = ctx;
    cs_error err;
    if (cs_layout_copy(&c->layout, &c->edited, &err) != CS_OK) fail_msg("copy: %s", err.message);
}

static void edit_teardown(void *ctx) { cs_layout_free(&((design_ctx *)ctx)->edited); }

static cs_status run_edit(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    return cs_layout_apply_edits(&c->edited, 1, &c->edit, err);
}

static cs_status run_opening_angles(void *ctx, cs_error *err)
{
    cs_angle_stats a;
    cs_status st = cs_layout_opening_angles(&((design_ctx *)ctx)->layout, NULL, 18, &a, err);
    cs_angle_stats_free(&a);
    return st;
}

static void compose_setup(void *ctx)
{
    design_ctx *c = ctx;
    cs_design_def dd = cs_layout_design_def(&c->layout, NULL);
    cs_error err;
    c->design = cs_design_create(&dd, &err);
    if (!c->design) fail_msg("design: %s", err.message);
}

static void compose_teardown(void *ctx) { cs_design_destroy(&((design_ctx *)ctx)->design); }

/* The layout of a design (of the lattice), and two lattices composed along a cut. */
static cs_status run_compose(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    double q[256];
    cs_layout_q(&c->layout, q);
    cs_layout A, B, C;
    cs_status st = cs_layout_from_design(c->design, q, c->layout.family, &A, err);
    cs_layout_free(&A);
    if (st != CS_OK) return st;
    cs_lattice_def la = cs_lattice_def_default(), lb = la;
    la.nx = 3, la.ny = 3, lb.nx = 3, lb.ny = 3, lb.origin[0] = 2;
    cs_compose_def cd = cs_compose_def_default();
    cd.point[0] = 2;
    memset(&B, 0, sizeof B);
    st = cs_layout_lattice(&la, &A, err);
    if (st == CS_OK) st = cs_layout_lattice(&lb, &B, err);
    if (st == CS_OK) st = cs_layout_compose(&A, &B, &cd, &C, err);
    if (st == CS_OK) cs_layout_free(&C);
    cs_layout_free(&A), cs_layout_free(&B);
    return st;
}

/* The edit language: every kind parsed, formatted back and applied to the lattice. */
static const char *const edit_specs[] = {
    "mobius:rx=20,height=0.5", "harmonic:polygon=0,0;3.5,0;3.5,3.5;0,3.5,weights=meanvalue",
    "bff:corners=0,3,15,12,angles=90,90,90,90", "bff:scale=0.1,gradient=0.01,0", "bff",
    "rbf:strength=0.2,extent=1,x=1.5,y=1.5", "drop-long:length=1.2", "remove:nodes=5,6"};

static cs_status run_edit_language(void *ctx, cs_error *err)
{
    design_ctx *c = ctx;
    cs_edit e;
    cs_status st = cs_edit_parse(c->spec, &e, err);
    if (st != CS_OK) return st;
    char *text = cs_edit_format(&e, err);
    if (!text) st = err->status;
    cs_free(text);
    if (st == CS_OK) st = cs_edit_apply(&c->edited, &e, err);
    cs_edit_free(&e);
    return st;
}

/* Every family from its options as text, with polar edits. */
static cs_status run_family_options(void *ctx, cs_error *err)
{
    (void)ctx;
    static const char *const opts[][2][2] = {
        {{"nx", "4"}, {"rotation", "10"}}, {{"ny", "3"}, {"origin", "1,2"}},
        {{"polar-edit", "twist:angle=20"}, {"polar-edit", "rbf:strength=0.05,extent=0.5,theta=30,rho=0.5"}},
        {{"copies", "4"}, {"power", "1.5"}}};
    cs_status st = CS_OK;
    for (int kind = 0; kind < 4 && st == CS_OK; ++kind) {
        cs_family_def def = cs_family_def_default((cs_family_kind)kind);
        def.nangular = 6, def.nrings = 3;
        for (int o = 0; o < 2 && st == CS_OK; ++o) st = cs_family_def_set(&def, opts[kind][o][0], opts[kind][o][1], err);
        cs_layout L;
        if (st == CS_OK) {
            st = cs_family_layout(&def, &L, err);
            cs_layout_free(&L);
        }
        cs_family_def_free(&def);
    }
    return st;
}

/* The square chart of a 3 x 3 grid of vertices bent into space (8 triangles, one interior vertex). */
static cs_status run_square_chart(void *ctx, cs_error *err)
{
    (void)ctx;
    double x[27], uv[18];
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 3; ++i) x[3 * (3 * j + i)] = i, x[3 * (3 * j + i) + 1] = j, x[3 * (3 * j + i) + 2] = 0.1 * i * j;
    int64_t tri[24], t = 0;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            int64_t a = 3 * j + i;
            int64_t q[6] = {a, a + 1, a + 4, a, a + 4, a + 3};
            memcpy(tri + 6 * t++, q, sizeof q);
        }
    return cs_mesh_square_chart(9, x, 8, tri, uv, err);
}

static void oom_design_family(void **state)
{
    (void)state;
    design_ctx c;
    memset(&c, 0, sizeof c);
    cs_error err;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = 4, ld.ny = 4;
    if (cs_layout_lattice(&ld, &c.layout, &err) != CS_OK) fail_msg("lattice: %s", err.message);
    for (int64_t s = 0; s < cs_layout_nsegments(&c.layout); ++s) c.layout.offsets[s] = 0.02 * (double)(s % 3 - 1);
    c.layout.xy[2 * 5] += 0.25; /* one segment longer than 1.2, for the drop-long edit */
    const oom_case families[] = {
        {"cs_layout_lattice (rectangular, rhombic)", NULL, run_family_lattices, NULL, NULL, 0, true},
        {"cs_layout_annulus (stubs, no stubs, rhombic)", NULL, run_family_annuli, NULL, NULL, 0, true},
        {"cs_layout_ring", NULL, run_family_ring, NULL, NULL, 0, true},
        {"cs_layout_annulus_polar", NULL, run_family_polar, NULL, NULL, 0, true},
        {"cs_layout_copy", NULL, run_layout_copy, NULL, NULL, 0, true},
        {"cs_layout_opening_angles", NULL, run_opening_angles, NULL, NULL, 0, true},
        {"cs_layout_from_design + cs_layout_compose", compose_setup, run_compose, compose_teardown, NULL, 0, true},
        {"cs_family_def_set + cs_family_layout", NULL, run_family_options, NULL, NULL, 0, true},
        {"cs_mesh_square_chart", NULL, run_square_chart, NULL, NULL, 0, true},
    };
    for (size_t i = 0; i < sizeof families / sizeof families[0]; ++i) oom_loop(&families[i], &c);
    /* every edit, on a fresh copy of the lattice */
    static const double square[8] = {0, 0, 3.5, 0, 3.5, 3.5, 0, 3.5};
    static const double hexagon[12] = {0, 0, 2, -0.5, 4, 0, 4, 3, 2, 3.5, 0, 3};
    c.rbf[0] = (cs_rbf_point){{1.5, 1.5}, 0.2, 1.0};
    c.rbf[1] = (cs_rbf_point){{0.5, 2.5}, -0.1, 0.7};
    c.remove[0] = 5, c.remove[1] = 6;
    double turn[16] = {0};
    int64_t loop[16], nb = cs_mesh_boundary_loop(c.layout.nnodes, c.layout.ntris, c.layout.tris, loop);
    for (int64_t k = 0; k < nb; ++k) turn[loop[k]] = 2 * CS_PI / (double)nb;
    cs_layout_edit edits[8];
    memset(edits, 0, sizeof edits);
    edits[0].kind = CS_EDIT_MOBIUS, edits[0].mobius = cs_mobius_def_default();
    edits[0].mobius.centre[0] = edits[0].mobius.centre[1] = 1.5, edits[0].mobius.radius = 3, edits[0].mobius.rot_x = 0.3;
    edits[1].kind = CS_EDIT_HARMONIC, edits[1].npoly = 4, edits[1].poly = square, edits[1].weights = CS_HARMONIC_COTAN;
    edits[2].kind = CS_EDIT_HARMONIC, edits[2].npoly = 6, edits[2].poly = hexagon;
    edits[2].weights = CS_HARMONIC_MEAN_VALUE;
    edits[3].kind = CS_EDIT_BFF, edits[3].bff_target = CS_BFF_SCALE;
    edits[4].kind = CS_EDIT_BFF, edits[4].bff_target = CS_BFF_CURVATURE, edits[4].bff_value = turn;
    edits[5].kind = CS_EDIT_RBF, edits[5].nrbf = 2, edits[5].rbf = c.rbf;
    edits[6].kind = CS_EDIT_DROP_LONG, edits[6].max_length = 1.2;
    edits[7].kind = CS_EDIT_REMOVE_NODES, edits[7].nremove = 2, edits[7].remove = c.remove;
    const char *names[8] = {"edit: Möbius", "edit: harmonic (cotangent)", "edit: harmonic (mean value)",
                            "edit: BFF (scale)", "edit: BFF (curvature)", "edit: RBF", "edit: drop long",
                            "edit: remove nodes"};
    for (int k = 0; k < 8; ++k) {
        c.edit = edits[k];
        oom_case e = {names[k], edit_setup, run_edit, edit_teardown, NULL, 0, true};
        oom_loop(&e, &c);
    }
    for (size_t k = 0; k < sizeof edit_specs / sizeof edit_specs[0]; ++k) {
        char name[64];
        snprintf(name, sizeof name, "cs_edit_parse/format/apply '%.20s'", edit_specs[k]);
        c.spec = edit_specs[k];
        oom_case e = {name, edit_setup, run_edit_language, edit_teardown, NULL, 0, false};
        oom_loop(&e, &c);
    }
    cs_layout_free(&c.layout);
}

/* ---------------------------------------------------------------------------------- */
/* Design optimization */

typedef struct opt_ctx {
    cs_layout layout; /* a 2 x 2 lattice (one cell), its design and variables */
    cs_design *design;
    double *q, *gq, *hq, *target; /* target: 3 per joint, the flat joints lifted */
    int64_t nj;
    cs_linkage *lk; /* made by setup */
} opt_ctx;

/* F = ½ Σ_j ‖x_j − x̂_j‖² / nj. */
static cs_status opt_target(void *ctx, const double *x, double *e, double *g, double *h, cs_error *err)
{
    (void)err;
    const opt_ctx *c = ctx;
    double w = 1.0 / (double)c->nj;
    *e = 0;
    for (int64_t i = 0; i < 3 * c->nj; ++i) {
        double d = x[i] - c->target[i];
        *e += 0.5 * w * d * d;
        if (g) g[i] += w * d;
    }
    for (int64_t j = 0; h && j < c->nj; ++j)
        for (int a = 0; a < 9; ++a) h[9 * j + a] = a % 4 == 0 ? w : 0.0;
    return CS_OK;
}

static void opt_setup(void *ctx)
{
    opt_ctx *c = ctx;
    cs_rod_edge_props props = {4e4, {1.3e-2, 0, 0.34}, 2e-2, 0};
    cs_design_linkage dl;
    cs_error err;
    if (cs_design_to_linkage_def(c->design, c->q, &props, &dl, &err) != CS_OK) fail_msg("design: %s", err.message);
    dl.def.average_angle = true;
    c->lk = cs_linkage_create(&dl.def, &err);
    cs_design_linkage_free(&dl);
    if (!c->lk) fail_msg("linkage: %s", err.message);
}

static void opt_teardown(void *ctx) { cs_linkage_destroy(&((opt_ctx *)ctx)->lk); }

/* The problem made (a deployment to 80°), evaluated with its gradient, and a Hessian product. */
static cs_status run_design_opt(void *ctx, cs_error *err)
{
    opt_ctx *c = ctx;
    cs_joint_potential target = {c, opt_target};
    cs_design_opt_def def = cs_design_opt_def_default();
    def.deploy.steps = 2;
    def.deploy.perturbation = 1e-3;
    cs_design_opt *o = cs_design_opt_create(c->design, c->q, c->lk, 80 * CS_DEG, &target, &def, err);
    if (!o) return err->status;
    cs_design_opt_eval ev;
    double ga, ha;
    cs_status st = cs_design_opt_evaluate(o, c->q, 80 * CS_DEG, &ev, c->gq, &ga, err);
    if (st == CS_OK) st = cs_design_opt_hvp(o, c->q, 0.1, c->hq, &ha, err);
    cs_design_opt_destroy(&o);
    return st;
}

/* A snapshot of the linkage and a joint potential set and removed. */
static cs_status run_snapshot(void *ctx, cs_error *err)
{
    opt_ctx *c = ctx;
    cs_joint_potential target = {c, opt_target};
    cs_linkage_snapshot *snap = cs_linkage_snapshot_create(c->lk, err);
    if (!snap) return err->status;
    cs_linkage_snapshot_restore(snap, c->lk);
    cs_linkage_snapshot_destroy(&snap);
    cs_status st = cs_linkage_set_joint_potential(c->lk, &target, err);
    if (st == CS_OK) st = cs_linkage_set_joint_potential(c->lk, NULL, err);
    return st;
}

static void oom_design_opt(void **state)
{
    (void)state;
    opt_ctx c;
    memset(&c, 0, sizeof c);
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = ld.ny = 2, ld.dx = ld.dy = 0.1;
    cs_error err;
    if (cs_layout_lattice(&ld, &c.layout, &err) != CS_OK) fail_msg("lattice: %s", err.message);
    for (int64_t s = 0; s < cs_layout_nsegments(&c.layout); ++s) c.layout.offsets[s] = 0.004 * (double)(s % 3 - 1);
    cs_design_def base = cs_design_def_default();
    base.edges_per_segment = 5;
    cs_design_def dd = cs_layout_design_def(&c.layout, &base);
    c.design = cs_design_create(&dd, &err);
    if (!c.design) fail_msg("design: %s", err.message);
    size_t nq = (size_t)cs_design_nvars(c.design);
    c.q = cs_malloc(nq * sizeof(double)), c.gq = cs_malloc(nq * sizeof(double)), c.hq = cs_malloc(nq * sizeof(double));
    cs_layout_q(&c.layout, c.q);
    c.nj = cs_design_njoints(c.design);
    c.target = cs_malloc(3 * (size_t)c.nj * sizeof(double));
    for (int64_t j = 0, k = 0; j < c.layout.nnodes; ++j) {
        if (cs_design_node_joint(c.design, j) < 0) continue;
        double x = c.layout.xy[2 * j] - 0.05, y = c.layout.xy[2 * j + 1] - 0.05;
        c.target[3 * k] = c.layout.xy[2 * j], c.target[3 * k + 1] = c.layout.xy[2 * j + 1];
        c.target[3 * k + 2] = 0.01 - 0.5 * (x * x + y * y), ++k;
    }
    const oom_case cases[] = {
        {"cs_design_opt_create + evaluate + hvp", opt_setup, run_design_opt, opt_teardown, NULL, 0, false},
        {"cs_linkage_snapshot_create, joint potential", opt_setup, run_snapshot, opt_teardown, NULL, 0, false},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
    cs_free(c.q), cs_free(c.gq), cs_free(c.hq), cs_free(c.target);
    cs_design_destroy(&c.design);
    cs_layout_free(&c.layout);
}

/* ---------------------------------------------------------------------------------- */
/* The optimizer: every backend on a small constrained problem, the Newton–CG state */

typedef struct optim_ctx {
    cs_opt_method method;
    unsigned char *saved; /* a state saved after a few iterations */
    size_t saved_size;
} optim_ctx;

/* min (x − 2)² + (y − 1)² inside the unit circle; allocates nothing. */
static cs_status optim_eval(void *ctx, const double *z, double *f, double *g, double *c, double *jac, cs_error *err)
{
    (void)ctx, (void)err;
    *f = (z[0] - 2) * (z[0] - 2) + (z[1] - 1) * (z[1] - 1);
    if (g) g[0] = 2 * (z[0] - 2), g[1] = 2 * (z[1] - 1);
    if (c) c[0] = 1 - z[0] * z[0] - z[1] * z[1];
    if (jac) jac[0] = -2 * z[0], jac[1] = -2 * z[1];
    return CS_OK;
}

static const double optim_lower[2] = {-3, -3}, optim_upper[2] = {3, 3};

static cs_opt_problem optim_problem(void)
{
    cs_opt_problem p = {.n = 2, .m = 1, .lower = optim_lower, .upper = optim_upper, .eval = optim_eval};
    return p;
}

static cs_status run_opt_minimize(void *ctx, cs_error *err)
{
    optim_ctx *c = ctx;
    cs_opt_problem p = optim_problem();
    cs_opt_def def = cs_opt_def_default();
    def.method = c->method;
    double z[2] = {0.1, -0.2};
    cs_opt_report r;
    return cs_opt_minimize(&p, &def, z, &r, err);
}

static cs_status run_opt_state(void *ctx, cs_error *err)
{
    optim_ctx *c = ctx;
    cs_opt_problem p = optim_problem();
    cs_opt_def def = cs_opt_def_default();
    double z[2] = {0.1, -0.2};
    cs_opt_state *s = NULL;
    unsigned char *buf = NULL;
    size_t size = 0;
    cs_status st = cs_opt_state_create(&p, &def, z, &s, err);
    if (st == CS_OK) st = cs_opt_state_save(s, &buf, &size, err);
    cs_opt_state_destroy(&s);
    cs_free(buf);
    if (st == CS_OK) st = cs_opt_state_load(c->saved, c->saved_size, &s, err);
    cs_opt_report r;
    if (st == CS_OK) st = cs_opt_state_run(s, &p, &def, z, &r, err);
    cs_opt_state_destroy(&s);
    return st;
}

static void oom_optimizer(void **state)
{
    (void)state;
    optim_ctx c = {.method = CS_OPT_NEWTON_CG};
    cs_opt_problem p = optim_problem();
    cs_opt_def def = cs_opt_def_default();
    def.max_iterations = 4;
    double z[2] = {0.1, -0.2};
    cs_opt_state *s = NULL;
    cs_opt_report r;
    cs_error err;
    if (cs_opt_state_create(&p, &def, z, &s, &err) != CS_OK) fail_msg("state: %s", err.message);
    cs_opt_state_run(s, &p, &def, z, &r, &err);
    if (cs_opt_state_save(s, &c.saved, &c.saved_size, &err) != CS_OK) fail_msg("save: %s", err.message);
    cs_opt_state_destroy(&s);
    const oom_case cases[] = {
        {"cs_opt_state_create + save, load + run", NULL, run_opt_state, NULL, NULL, 0, true},
        {"cs_opt_minimize", NULL, run_opt_minimize, NULL, NULL, 0, true},
    };
    oom_loop(&cases[0], &c);
    for (int m = CS_OPT_NEWTON_CG; m <= CS_OPT_SLSQP; ++m) { /* each backend's own allocations */
        c.method = (cs_opt_method)m;
        oom_loop(&cases[1], &c);
    }
    cs_free(c.saved);
}

/* ---------------------------------------------------------------------------------- */
/* Swept meshes, the atomic writer, whole-file reading */

typedef struct files_ctx {
    char dir[64], out[64], big[128];
    size_t big_size;
} files_ctx;

/* Two polylines with frames, an L-shaped outline, OBJ and PLY with values. */
static cs_status run_rods_mesh(void *ctx, cs_error *err)
{
    files_ctx *c = ctx;
    static const double pts[] = {0, 0, 0, 1, 0, 0, 2, 0.5, 0}, d1[] = {0, 1, 0, 0, 1, 0}, d2[] = {0, 0, 1, 0, 0, 1};
    static const double vals[] = {1, 2, 3}, outline[] = {0, 0, 0.1, 0, 0.1, 0.02, 0.02, 0.02, 0.02, 0.1, 0, 0.1};
    cs_export_polyline lines[2] = {{3, pts, d1, d2, vals}, {2, pts + 3, d1, d2, vals}};
    cs_export_rods scene = {2, lines, 6, outline, 0, NULL, 0, 0};
    char path[128];
    snprintf(path, sizeof path, "%s/rods.ply", c->out);
    return cs_export_rods_mesh(path, &scene, err);
}

static cs_status run_rods_obj(void *ctx, cs_error *err)
{
    files_ctx *c = ctx;
    static const double pts[] = {0, 0, 0, 1, 0, 0, 2, 0.5, 0}, d1[] = {0, 1, 0, 0, 1, 0}, d2[] = {0, 0, 1, 0, 0, 1};
    static const double outline[] = {0, 0, 0.1, 0, 0.1, 0.02, 0, 0.02};
    cs_export_polyline line = {3, pts, d1, d2, NULL};
    cs_export_rods scene = {1, &line, 4, outline, 2, "stress", 0, 0};
    char path[128];
    snprintf(path, sizeof path, "%s/rods.OBJ", c->out);
    return cs_export_rods_mesh(path, &scene, err);
}

/* A file written piece by piece, with a printf longer than the writer's stack buffer. */
static cs_status run_atomic(void *ctx, cs_error *err)
{
    files_ctx *c = ctx;
    char path[128], line[2000];
    snprintf(path, sizeof path, "%s/pieces.txt", c->out);
    memset(line, 'x', sizeof line - 1);
    line[sizeof line - 1] = '\0';
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_status st = cs_atomic_write(f, "head\n", 5, err);
    if (st == CS_OK) st = cs_atomic_printf(f, err, "%d %s\n", 42, line);
    if (st != CS_OK) {
        cs_atomic_abort(&f);
        return st;
    }
    return cs_atomic_commit(&f, err);
}

static cs_status run_write_file(void *ctx, cs_error *err)
{
    files_ctx *c = ctx;
    char path[128];
    snprintf(path, sizeof path, "%s/whole.txt", c->out);
    return cs_write_file_atomic(path, "whole\n", 6, err);
}

/* A file of several read chunks. */
static cs_status run_read_file(void *ctx, cs_error *err)
{
    files_ctx *c = ctx;
    size_t n;
    char *text = cs_read_file(c->big, &n, err);
    if (!text) return err->status;
    if (n != c->big_size) fail_msg("cs_read_file: %zu bytes, want %zu", n, c->big_size);
    cs_free(text);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Loads: the cshell.loads/1 reader and the loads set on a linkage */

static const char loads_text[] =
    "{\"format\": \"cshell.loads/1\", \"self_weight\": {\"g\": 9.81},\n"
    " \"joint_loads\": [{\"joint\": 4, \"force\": [0, 0, -1], \"couple\": [0, 0, 0.1]}],\n"
    " \"vertex_loads\": [{\"segment\": 1, \"vertex\": 2, \"force\": [0, 1, 0]}],\n"
    " \"distributed_loads\": [{\"load\": [0, 0, -3]}],\n"
    " \"supports\": [{\"joint\": 0, \"type\": \"pinned\"}, {\"joint\": 8, \"type\": \"sliding\", \"normal\": [0, 0, 1]}],\n"
    " \"deployment\": \"torque\"}\n";

static cs_status run_loads_parse(void *ctx, cs_error *err)
{
    (void)ctx;
    cs_loads_file *f = cs_loads_file_parse(loads_text, "loads.json", err);
    cs_status st = f ? CS_OK : err ? err->status : CS_ERR_NOMEM;
    cs_loads_file_destroy(&f);
    return st;
}

typedef struct loads_ctx {
    cs_linkage *lk;
    cs_loads_file *f;
} loads_ctx;

static cs_status run_set_loads(void *ctx, cs_error *err)
{
    loads_ctx *c = ctx;
    cs_status st = cs_linkage_set_loads(c->lk, cs_loads_file_loads(c->f), err);
    cs_linkage_set_loads(c->lk, NULL, NULL);
    return st;
}

static void oom_loads(void **state)
{
    (void)state;
    oom_case c = {"cs_loads_file_parse", NULL, run_loads_parse, NULL, NULL, 0, true};
    oom_loop(&c, NULL);
    cs_test_net g = cs_test_rhombic_net();
    loads_ctx lc = {cs_test_net_linkage(&g), cs_loads_file_parse(loads_text, "loads.json", NULL)};
    assert_non_null(lc.f);
    oom_case s = {"cs_linkage_set_loads", NULL, run_set_loads, NULL, NULL, 0, false};
    oom_loop(&s, &lc);
    cs_loads_file_destroy(&lc.f);
    cs_linkage_destroy(&lc.lk);
}

static void oom_files(void **state)
{
    (void)state;
    files_ctx c;
    memset(&c, 0, sizeof c);
    oom_dir_make(c.dir, sizeof c.dir);
    oom_dir_make(c.out, sizeof c.out);
    snprintf(c.big, sizeof c.big, "%s/big.txt", c.dir);
    c.big_size = 20000;
    char *big = cs_malloc(c.big_size + 1);
    memset(big, 'y', c.big_size);
    big[c.big_size] = '\0';
    write_input(c.big, big);
    cs_free(big);
    const oom_case cases[] = {
        {"cs_export_rods_mesh (PLY)", NULL, run_rods_mesh, NULL, c.out, 0, true},
        {"cs_export_rods_mesh (OBJ)", NULL, run_rods_obj, NULL, c.out, 0, true},
        {"cs_atomic_open + write + printf + commit", NULL, run_atomic, NULL, c.out, 0, false},
        {"cs_write_file_atomic", NULL, run_write_file, NULL, c.out, 0, true},
        {"cs_read_file", NULL, run_read_file, NULL, NULL, 0, false},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) oom_loop(&cases[i], &c);
    oom_dir_remove(c.dir);
    oom_dir_remove(c.out);
}

int test_oom_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_teardown(oom_rod, oom_teardown),
        cmocka_unit_test_teardown(oom_sparse, oom_teardown),
        cmocka_unit_test_teardown(oom_section, oom_teardown),
        cmocka_unit_test_teardown(oom_linkage, oom_teardown),
        cmocka_unit_test_teardown(oom_scenario, oom_teardown),
        cmocka_unit_test_teardown(oom_design, oom_teardown),
        cmocka_unit_test_teardown(oom_design_family, oom_teardown),
        cmocka_unit_test_teardown(oom_design_opt, oom_teardown),
        cmocka_unit_test_teardown(oom_optimizer, oom_teardown),
        cmocka_unit_test_teardown(oom_loads, oom_teardown),
        cmocka_unit_test_teardown(oom_files, oom_teardown),
    };
    return cmocka_run_group_tests_name("oom", tests, NULL, NULL);
}
