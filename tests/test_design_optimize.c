/* Design optimization runs (cshell/design_optimize.h): an optimization that must recover a design
 * whose deployed joints are the target (the target is reachable, so the deviation must fall by a
 * large measured factor), a run saved and resumed against the same run uninterrupted, checkpoints
 * of another problem or damaged ones refused, a deployed angle outside its bounds, and a stress limit
 * that must end below the stress of the same run without it. Design: a
 * 3 x 3 grid of curved beams with free stubs (tests/design_grid.h). */
#include "test_util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/design_optimize.h"
#include "cshell/section.h"
#include "cshell/target.h"
#include "design_grid.h"
#include "mesh_gen.h"

#define ALPHA (70 * CS_DEG)

typedef struct fixture {
    cs_test_design_grid g;
    cs_linkage *lk;
    cs_target *target;
    double *goal; /* the target joints (3 nj) */
    int64_t nj;
    double alpha; /* the deployed angle of the target and of the start (ALPHA) */
} fixture;

static const cs_rod_edge_props PROPS = {2e9 * 2e-5, {2e9 * 6.7e-12, 0, 2e9 * 1.7e-10}, 8e8 * 2.5e-11, 0};

/* The flat linkage of the grid at q, in average-angle mode. */
static cs_linkage *flat_linkage(fixture *f, const double *q)
{
    cs_design_linkage dl;
    assert_int_equal(cs_design_to_linkage_def(f->g.d, q, &PROPS, &dl, NULL), CS_OK);
    dl.def.average_angle = true;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&dl.def, &err);
    if (!lk) fail_msg("%s", err.message);
    cs_design_linkage_free(&dl);
    return lk;
}

static cs_design_optimize_def run_def(void)
{
    cs_design_optimize_def d = cs_design_optimize_def_default();
    d.problem.deploy.steps = 6;
    d.problem.deploy.perturbation = 1e-3;
    d.w_fairness = 0.01;
    return d;
}

/* Deployed joints of design q (attracted weakly to its flat joints): the target. */
static void deployed_joints(fixture *f, const double *q, double *out)
{
    cs_linkage *lk = flat_linkage(f, q);
    const double *x = cs_linkage_state(lk);
    cs_target_def td = cs_target_def_default();
    double *flat = cs_malloc(sizeof(double) * 3 * (size_t)f->nj);
    for (int64_t j = 0; j < f->nj; ++j) memcpy(flat + 3 * j, x + cs_linkage_joint_var(lk, j), 3 * sizeof(double));
    td.length_scale = 1, td.njoints = f->nj, td.positions = flat;
    cs_error err;
    cs_target *t = cs_target_create(&td, &err);
    assert_non_null(t);
    cs_joint_potential pot = cs_target_joint_potential(t);
    cs_design_opt_def od = run_def().problem;
    cs_design_opt *o = cs_design_opt_create(f->g.d, q, lk, f->alpha, &pot, &od, &err);
    if (!o) fail_msg("%s", err.message);
    x = cs_linkage_state(lk);
    for (int64_t j = 0; j < f->nj; ++j) memcpy(out + 3 * j, x + cs_linkage_joint_var(lk, j), 3 * sizeof(double));
    cs_design_opt_destroy(&o);
    cs_target_destroy(&t);
    cs_linkage_destroy(&lk);
    cs_free(flat);
}

/* The grid, and as target the deployed joints (at alpha) of the grid with its nodes moved smoothly. */
static void build_at(fixture *f, double alpha)
{
    memset(f, 0, sizeof *f);
    f->alpha = alpha;
    cs_test_design_grid_def gd = cs_test_design_grid_def_default();
    gd.jitter = 0.05, gd.offset = 0.1;
    gd.options.edges_per_segment = 6;
    cs_test_design_grid_build(&gd, &f->g);
    f->lk = flat_linkage(f, f->g.q);
    f->nj = cs_linkage_njoints(f->lk);
    int64_t nq = cs_design_nvars(f->g.d), nn = cs_design_nnodes(f->g.d);
    double *qs = cs_malloc(sizeof(double) * (size_t)nq);
    memcpy(qs, f->g.q, sizeof(double) * (size_t)nq);
    for (int64_t i = 0; i < nn; ++i) { /* a smooth in-plane swirl of up to 0.06 m */
        double x = qs[2 * i], y = qs[2 * i + 1];
        qs[2 * i] += 0.06 * sin(0.7 * y), qs[2 * i + 1] += 0.04 * cos(0.5 * x);
    }
    f->goal = cs_malloc(sizeof(double) * 3 * (size_t)f->nj);
    deployed_joints(f, qs, f->goal);
    cs_free(qs);
    cs_target_def td = cs_target_def_default();
    td.length_scale = 1, td.njoints = f->nj, td.positions = f->goal;
    f->target = cs_target_create(&td, NULL);
    assert_non_null(f->target);
}

static void build(fixture *f) { build_at(f, ALPHA); }

static void teardown(fixture *f)
{
    cs_target_destroy(&f->target);
    cs_linkage_destroy(&f->lk);
    cs_test_design_grid_free(&f->g);
    cs_free(f->goal);
}

static cs_design_optimizer *make(fixture *f, const cs_design_optimize_def *def)
{
    cs_joint_potential pot = cs_target_joint_potential(f->target);
    cs_error err;
    cs_design_optimizer *o = cs_design_optimizer_create(f->g.d, f->g.q, f->lk, f->alpha, &pot, def, &err);
    if (!o) fail_msg("cs_design_optimizer_create: %s", err.message);
    return o;
}

/* Largest joint distance to the target at the problem's current equilibrium. */
static double max_deviation(fixture *f, cs_design_optimizer *o)
{
    cs_linkage *lk = cs_design_opt_linkage(cs_design_optimizer_problem(o));
    const double *x = cs_linkage_state(lk);
    double m = 0;
    for (int64_t j = 0; j < f->nj; ++j) {
        const double *p = x + cs_linkage_joint_var(lk, j);
        m = fmax(m, sqrt(pow(p[0] - f->goal[3 * j], 2) + pow(p[1] - f->goal[3 * j + 1], 2) +
                         pow(p[2] - f->goal[3 * j + 2], 2)));
    }
    return m;
}

static void optimize_recovers_reachable_target(void **state)
{
    (void)state;
    fixture f;
    build(&f);
    cs_design_optimize_def def = run_def();
    def.optimizer.max_iterations = 40;
    cs_design_optimizer *o = make(&f, &def);
    double dev0 = max_deviation(&f, o);
    int64_t n;
    double J0 = cs_design_optimizer_history(o, &n)[0].objective;
    cs_opt_report rep;
    cs_error err;
    cs_status st = cs_design_optimizer_run(o, &rep, &err);
    if (st != CS_OK && st != CS_NOT_CONVERGED) fail_msg("run: %s (%s)", err.message, rep.message);
    cs_design_opt_eval ev;
    assert_int_equal(cs_design_optimizer_settle(o, &ev, &err), CS_OK);
    double dev1 = max_deviation(&f, o);
    const cs_design_optimize_row *rows = cs_design_optimizer_history(o, &n);
    printf("    %s after %lld iterations, %lld solves: J %.4g -> %.4g, max deviation %.4g -> %.4g m (factor %.1f)\n",
           cs_opt_status_name(rep.status), (long long)rep.iterations, (long long)rows[n - 1].evaluations, J0,
           ev.objective, dev0, dev1, dev0 / dev1);
    assert_true(rep.feasible);
    assert_true(ev.objective < 0.2 * J0);
    assert_true(dev1 < dev0 / 8); /* measured factor about 20 */
    for (int64_t k = 1; k < n; ++k) assert_true(rows[k].iteration == rows[k - 1].iteration + 1);
    cs_design_optimizer_destroy(&o);
    teardown(&f);
}

static void optimize_resume_matches_uninterrupted(void **state)
{
    (void)state;
    fixture f;
    build(&f);
    cs_design_optimize_def def = run_def();
    def.optimizer.max_iterations = 10;
    cs_design_optimizer *a = make(&f, &def);
    cs_opt_report rep;
    cs_error err;
    cs_design_optimizer_run(a, &rep, &err);
    int64_t nq = cs_design_nvars(f.g.d), na, nb;
    double *qa = cs_malloc(sizeof(double) * (size_t)nq);
    memcpy(qa, cs_design_optimizer_best_q(a), sizeof(double) * (size_t)nq);
    const cs_design_optimize_row *ra0 = cs_design_optimizer_history(a, &na);
    cs_design_optimize_row *ra = cs_malloc(sizeof *ra * (size_t)na);
    memcpy(ra, ra0, sizeof *ra * (size_t)na);
    double Ja = ra[na - 1].objective;
    cs_design_optimizer_destroy(&a);
    /* two iterations, saved; a new run (new linkage, same inputs) loads it and goes on to ten */
    def.optimizer.max_iterations = 2;
    cs_linkage_destroy(&f.lk);
    f.lk = flat_linkage(&f, f.g.q);
    cs_design_optimizer *b = make(&f, &def);
    cs_design_optimizer_run(b, &rep, &err);
    unsigned char *buf = NULL;
    size_t size = 0;
    assert_int_equal(cs_design_optimizer_save(b, &buf, &size, &err), CS_OK);
    cs_design_optimizer_destroy(&b);
    cs_linkage_destroy(&f.lk);
    f.lk = flat_linkage(&f, f.g.q);
    def.optimizer.max_iterations = 10;
    b = make(&f, &def);
    if (cs_design_optimizer_load(b, buf, size, &err) != CS_OK) fail_msg("load: %s", err.message);
    cs_design_optimizer_run(b, &rep, &err);
    const double *qb = cs_design_optimizer_best_q(b);
    double dq = 0, qn = 0;
    for (int64_t i = 0; i < nq; ++i) dq = fmax(dq, fabs(qb[i] - qa[i])), qn = fmax(qn, fabs(qa[i]));
    const cs_design_optimize_row *rb = cs_design_optimizer_history(b, &nb);
    printf("    resumed run: %s (%s), %lld iterations\n", cs_opt_status_name(rep.status), rep.message, (long long)rep.iterations);
    printf("    resumed: %lld rows (uninterrupted %lld), J %.12g vs %.12g, max |dq| / |q| = %.3e\n", (long long)nb,
           (long long)na, rb[nb - 1].objective, Ja, dq / qn);
    /* The restored equilibrium, its factorization and its adjoint gradient are bitwise the saved ones,
     * and an uninterrupted run restores every accepted iterate the same way before going on: the
     * resumed run must be the same run, to the last bit (a wrong restored state differs by 1e-2). */
    assert_int_equal(nb, na);
    for (int64_t k = 0; k < nb; ++k)
        if (rb[k].objective != ra[k].objective) fail_msg("row %lld: J %.17g vs %.17g", (long long)k, rb[k].objective, ra[k].objective);
    assert_true(dq == 0);
    /* damaged and foreign checkpoints */
    assert_int_equal(cs_design_optimizer_load(b, buf, size - 1, &err), CS_ERR_PARSE);
    buf[0] = 'X';
    assert_int_equal(cs_design_optimizer_load(b, buf, size, &err), CS_ERR_PARSE);
    cs_free(buf);
    cs_free(qa);
    cs_free(ra);
    cs_design_optimizer_destroy(&b);
    teardown(&f);
}

/* A 6-fold symmetric design (examples/designs/ring_copies.json) fitted to a sphere whose mesh has
 * the same symmetry (48 sectors): optimized through its reduced variables, it stays exactly symmetric
 * and still improves. */
static void optimize_keeps_symmetry(void **state)
{
    (void)state;
    cs_error err;
    cs_design_file *f = cs_design_file_load("examples/designs/ring_copies.json", &err);
    if (!f) fail_msg("%s", err.message);
    const cs_design_symmetry *sym = cs_design_file_symmetry(f);
    assert_non_null(sym);
    cs_linkage_file *lf = cs_design_file_linkage(f, &err);
    cs_linkage *lk = lf ? cs_linkage_file_create(lf, &err) : NULL;
    if (!lk) fail_msg("%s", err.message);
    cs_test_rng rng = {3};
    test_mesh m = test_mesh_sphere(24, 48, 0, &rng);
    for (int64_t i = 0; i < m.nv; ++i) m.v[3 * i] *= 0.45, m.v[3 * i + 1] *= 0.45, m.v[3 * i + 2] = 0.45 * m.v[3 * i + 2] - 0.3;
    cs_trimesh *mesh = test_mesh_create(&m);
    cs_target_def td = cs_target_def_default();
    td.mesh = mesh, td.length_scale = 0.6, td.njoints = cs_linkage_njoints(lk);
    cs_target *t = cs_target_create(&td, &err);
    if (!t) fail_msg("%s", err.message);
    cs_joint_potential pot = cs_target_joint_potential(t);
    cs_design_optimize_def def = cs_design_optimize_def_default();
    def.symmetry = sym, def.optimizer.max_iterations = 8;
    double alpha = cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)] - 15 * CS_DEG;
    cs_design *d = cs_design_file_design(f);
    cs_design_optimizer *o = cs_design_optimizer_create(d, cs_design_file_q(f), lk, alpha, &pot, &def, &err);
    if (!o) fail_msg("%s", err.message);
    cs_opt_report rep;
    cs_status st = cs_design_optimizer_run(o, &rep, &err);
    if (st != CS_OK && st != CS_NOT_CONVERGED) fail_msg("run: %s (%s)", err.message, rep.message);
    int64_t n, nq = cs_design_nvars(d);
    const cs_design_optimize_row *rows = cs_design_optimizer_history(o, &n);
    const double *q = cs_design_optimizer_best_q(o);
    double *z = cs_malloc(sizeof(double) * (size_t)(nq + cs_design_symmetry_nvars(sym))), *qs = z + cs_design_symmetry_nvars(sym);
    double off = cs_design_symmetry_project(sym, q, z, qs), moved = 0;
    for (int64_t i = 0; i < nq; ++i) moved = fmax(moved, fabs(q[i] - cs_design_file_q(f)[i]));
    printf("    %lld of %lld variables, %lld iterations: J %.4g -> %.4g; design moved up to %.3g m, off its "
           "symmetric copy by %.2e m\n", (long long)cs_design_symmetry_nvars(sym), (long long)nq,
           (long long)rep.iterations, rows[0].objective, rows[n - 1].objective, moved, off);
    assert_true(rows[n - 1].objective < 0.9 * rows[0].objective);
    assert_true(moved > 1e-3 && off < 1e-15);
    cs_free(z);
    cs_design_optimizer_destroy(&o);
    cs_target_destroy(&t);
    cs_trimesh_destroy(&mesh);
    test_mesh_free(&m);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&lf);
    cs_design_file_destroy(&f);
}

/* The section of PROPS (2 mm along u, 10 mm along v) with E = 2 GPa, G = 0.8 GPa, for every segment. */
static cs_stress_material *stress_materials(const cs_linkage *lk, cs_section **sec)
{
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.002, sd.height = 0.01;
    *sec = cs_section_create(&sd, NULL);
    assert_non_null(*sec);
    int64_t ns = cs_linkage_nsegments(lk);
    cs_stress_material *m = cs_malloc(sizeof *m * (size_t)ns);
    for (int64_t s = 0; s < ns; ++s) m[s] = (cs_stress_material){*sec, 2e9, 8e8};
    return m;
}

/* A run (max_iterations) with or without a stress limit: the best design's p-norm S and largest stress. */
static void stress_run(fixture *f, const cs_stress_material *mat, double yield, double fraction, int iterations,
                       double *S, double *smax, double *S0, bool *feasible)
{
    cs_linkage_destroy(&f->lk);
    f->lk = flat_linkage(f, f->g.q);
    cs_design_optimize_def def = run_def();
    def.optimizer.max_iterations = iterations;
    def.max_stress_fraction = fraction, def.yield_stress = yield, def.stress_materials = mat;
    cs_design_optimizer *o = make(f, &def);
    cs_error err;
    cs_design_opt *p = cs_design_optimizer_problem(o);
    if (S0) assert_int_equal(cs_design_opt_stress(p, mat, 8, S0, NULL, NULL, NULL, &err), CS_OK);
    cs_opt_report rep;
    cs_status st = cs_design_optimizer_run(o, &rep, &err);
    if (st != CS_OK && st != CS_NOT_CONVERGED) fail_msg("run: %s (%s)", err.message, rep.message);
    assert_int_equal(cs_design_optimizer_settle(o, NULL, &err), CS_OK);
    assert_int_equal(cs_design_opt_stress(p, mat, 8, S, smax, NULL, NULL, &err), CS_OK);
    *feasible = rep.feasible;
    printf("    limit %s: %s after %lld iterations: S %.6e Pa, max %.6e Pa, max deviation %.4g m\n",
           fraction > 0 ? "on" : "off", cs_opt_status_name(rep.status), (long long)rep.iterations, *S, *smax,
           max_deviation(f, o));
    cs_design_optimizer_destroy(&o);
}

/* The stress limit 1 − S/(f σ_yield) ≥ 0 as the optimizer's second constraint, on the grid deployed to
 * 85 degrees (in its plane: in-plane bending): a run without the limit ends at S_free; the same run
 * with σ_yield = S_free and f = 0.8 must end feasible, with S ≤ 0.8 S_free and a largest stress well
 * below the free run's. */
static void optimize_with_stress_limit(void **state)
{
    (void)state;
    fixture f;
    build_at(&f, 85 * CS_DEG);
    cs_section *sec;
    cs_stress_material *mat = stress_materials(f.lk, &sec);
    double S_free, max_free, S_lim, max_lim, S0;
    bool feas;
    stress_run(&f, mat, 0, 0, 15, &S_free, &max_free, &S0, &feas);
    stress_run(&f, mat, S_free, 0.8, 15, &S_lim, &max_lim, NULL, &feas);
    printf("    start S0 %.6e Pa; with the limit 0.8 S_free: S / S_free %.4f, max / max_free %.4f\n", S0,
           S_lim / S_free, max_lim / max_free);
    /* measured: S / S_free 0.44, max / max_free 0.44 (the start, S0 = 9 S_free, is far above the limit) */
    assert_true(feas);
    assert_true(S_lim <= 0.8 * S_free * (1 + 1e-6));
    assert_true(max_lim < 0.6 * max_free);
    /* no yield stress: refused */
    cs_design_optimize_def def = run_def();
    def.max_stress_fraction = 0.8, def.stress_materials = mat;
    cs_joint_potential pot = cs_target_joint_potential(f.target);
    cs_error err;
    assert_null(cs_design_optimizer_create(f.g.d, f.g.q, f.lk, ALPHA, &pot, &def, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    printf("    %s\n", err.message);
    cs_free(mat);
    cs_section_destroy(&sec);
    teardown(&f);
}

static void optimize_refuses_bad_options(void **state)
{
    (void)state;
    fixture f;
    build(&f);
    cs_design_optimize_def def = run_def();
    def.alpha_upper = 60 * CS_DEG; /* below the start angle */
    cs_joint_potential pot = cs_target_joint_potential(f.target);
    cs_error err;
    assert_null(cs_design_optimizer_create(f.g.d, f.g.q, f.lk, ALPHA, &pot, &def, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    printf("    %s\n", err.message);
    def = run_def();
    def.w_fairness = -1;
    assert_null(cs_design_optimizer_create(f.g.d, f.g.q, f.lk, ALPHA, &pot, &def, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    teardown(&f);
}

int test_design_optimize_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(optimize_recovers_reachable_target),
        cmocka_unit_test(optimize_resume_matches_uninterrupted),
        cmocka_unit_test(optimize_keeps_symmetry),
        cmocka_unit_test(optimize_with_stress_limit),
        cmocka_unit_test(optimize_refuses_bad_options),
    };
    return cmocka_run_group_tests_name("design_optimize", tests, NULL, NULL);
}
