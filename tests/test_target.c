/* Tests of the target-fitting term (thesis eq. 3.4): value against its formula, gradient and
 * Hessian blocks against central differences, the weights' normalization, targets without a
 * mesh, refused definitions and joints, no allocation while evaluating. */
#include <string.h>

#include "cshell/linkage_format.h"
#include "cshell/target.h"
#include "mesh_gen.h"
#include "test_alloc.h"

enum { NJ = 100 };

/* Joints scattered around a bumpy height field (faces, edges and vertices closest), their target
 * positions nearby, random weights (some zero). */
typedef struct fixture {
    test_mesh g;
    cs_trimesh *mesh;
    double joints[3 * NJ], targets[3 * NJ], ws[NJ], wt[NJ];
} fixture;

static void fixture_make(fixture *f)
{
    cs_test_rng rng = {2024};
    f->g = test_mesh_heightfield(10, 8, 1.0, 0.8, 0.25, 0.02, &rng);
    f->mesh = test_mesh_create(&f->g);
    for (int j = 0; j < NJ; ++j) {
        for (int k = 0; k < 3; ++k) {
            f->joints[3 * j + k] = cs_test_uniform(&rng, -0.2, 1.2) * (k == 2 ? 0.5 : 1.0);
            f->targets[3 * j + k] = f->joints[3 * j + k] + cs_test_uniform(&rng, -0.1, 0.1);
        }
        f->ws[j] = j % 7 == 0 ? 0 : cs_test_uniform(&rng, 0, 2);
        f->wt[j] = j % 5 == 0 ? 0 : cs_test_uniform(&rng, 0, 3);
    }
}

static void fixture_free(fixture *f)
{
    cs_trimesh_destroy(&f->mesh);
    test_mesh_free(&f->g);
}

static cs_target *make_target(const cs_target_def *d)
{
    cs_error err;
    cs_target *t = cs_target_create(d, &err);
    if (!t) fail_msg("cs_target_create: %s", err.message);
    return t;
}

/* The feature of the closest point to x as one code: (triangle, face), (its two vertices,
 * edge) or (vertex, vertex). */
static int64_t feature_code(const cs_trimesh *m, const double x[3])
{
    cs_trimesh_hit h;
    assert_int_equal(cs_trimesh_closest(m, x, &h, NULL), CS_OK);
    const int64_t *t = cs_trimesh_triangles(m) + 3 * h.triangle;
    int64_t a = t[h.local < 0 ? 0 : h.local], b = t[(h.local + 1) % 3];
    int64_t id = h.feature == CS_TRIMESH_VERTEX ? h.vertex
                 : h.feature == CS_TRIMESH_FACE ? h.triangle
                                                : (a < b ? a : b) * cs_trimesh_nvertices(m) + (a < b ? b : a);
    return 3 * id + h.feature;
}

/* T against eq. 3.4 written out, with weights [w / Σ w]. */
static void target_value_follows_the_formula(void **state)
{
    (void)state;
    fixture f;
    fixture_make(&f);
    cs_target_def d = cs_target_def_default();
    d.weight = 6e5, d.length_scale = cs_target_length_scale(f.joints, NJ);
    d.mesh = f.mesh, d.njoints = NJ, d.positions = f.targets, d.surface_weights = f.ws, d.position_weights = f.wt;
    cs_target *t = make_target(&d);
    double sws = 0, swt = 0;
    for (int j = 0; j < NJ; ++j) sws += f.ws[j], swt += f.wt[j];
    double s = 0, dev[NJ], check_ws = 0, check_wt = 0;
    assert_int_equal(cs_target_deviations(t, f.joints, dev, NULL), CS_OK);
    for (int j = 0; j < NJ; ++j) {
        cs_trimesh_hit h;
        cs_trimesh_closest(f.mesh, f.joints + 3 * j, &h, NULL);
        double e = 0;
        for (int k = 0; k < 3; ++k) e += (f.joints[3 * j + k] - f.targets[3 * j + k]) * (f.joints[3 * j + k] - f.targets[3 * j + k]);
        s += f.ws[j] / sws * h.sqdist + f.wt[j] / swt * e;
        assert_true(fabs(dev[j] - sqrt(h.sqdist)) <= 1e-15 * sqrt(h.sqdist));
        check_ws += cs_target_surface_weights(t)[j], check_wt += cs_target_position_weights(t)[j];
        assert_true(fabs(cs_target_surface_weights(t)[j] - f.ws[j] / sws) <= 1e-16);
    }
    double expect = d.weight / (2 * d.length_scale * d.length_scale) * s, v;
    assert_int_equal(cs_target_eval(t, f.joints, &v, NULL, NULL, NULL), CS_OK);
    printf("    T = %.6g (w_T 6e5, l0 %.4g m)\n", v, d.length_scale);
    CS_CHECK_REL("T vs eq. 3.4", fabs(v - expect) / expect, 1e-14);
    CS_CHECK_REL("normalized weights sum to one", fabs(check_ws - 1) + fabs(check_wt - 1), 1e-14);
    assert_int_equal(cs_target_njoints(t), NJ);
    cs_target_destroy(&t);
    assert_null(t);

    /* a bounding-box diagonal: of (0,0,0), (1,2,2) is 3 */
    double p[] = {0, 0, 0, 1, 2, 2, 0.5, 1, 1};
    assert_true(cs_target_length_scale(p, 3) == 3.0 && cs_target_length_scale(p, 0) == 0);
    fixture_free(&f);
}

/* Gradient and Hessian blocks of T (mesh and positions, or either alone) against central
 * differences, at joint positions whose six difference points keep every joint's feature. */
static void target_derivatives_match_finite_differences(void **state)
{
    (void)state;
    fixture f;
    fixture_make(&f);
    for (int which = 0; which < 3; ++which) {
        cs_target_def d = cs_target_def_default();
        d.weight = 2.5, d.length_scale = 1.3, d.njoints = NJ;
        if (which != 1) d.mesh = f.mesh, d.surface_weights = f.ws;
        if (which != 2) d.positions = f.targets, d.position_weights = f.wt;
        cs_target *t = make_target(&d);
        static double grad[3 * NJ], hess[9 * NJ], gp[3 * NJ], gm[3 * NJ];
        double v, h = 1e-5; /* T is piecewise quadratic: no truncation error within a feature */
        assert_int_equal(cs_target_eval(t, f.joints, &v, grad, hess, NULL), CS_OK);
        /* floors for joints whose gradient or block vanishes (zero weights): 1e-3 of the largest */
        double worst_g = 0, worst_h = 0, worst_off = 0, gmax = 0, hmax = 0;
        for (int j = 0; j < NJ; ++j) {
            gmax = fmax(gmax, sqrt(grad[3 * j] * grad[3 * j] + grad[3 * j + 1] * grad[3 * j + 1] + grad[3 * j + 2] * grad[3 * j + 2]));
            double hn = 0;
            for (int k = 0; k < 9; ++k) hn += hess[9 * j + k] * hess[9 * j + k];
            hmax = fmax(hmax, sqrt(hn));
        }
        int tested = 0, by_feature[3] = {0, 0, 0};
        for (int j = 0; j < NJ; ++j) {
            double gfd[3], Hfd[9];
            int64_t code = feature_code(f.mesh, f.joints + 3 * j);
            bool same = true;
            for (int k = 0; k < 3; ++k) {
                double x[3 * NJ], vp, vm;
                memcpy(x, f.joints, sizeof x);
                x[3 * j + k] += h;
                assert_int_equal(cs_target_eval(t, x, &vp, gp, NULL, NULL), CS_OK);
                same = same && feature_code(f.mesh, x + 3 * j) == code;
                x[3 * j + k] -= 2 * h;
                assert_int_equal(cs_target_eval(t, x, &vm, gm, NULL, NULL), CS_OK);
                same = same && feature_code(f.mesh, x + 3 * j) == code;
                gfd[k] = (vp - vm) / (2 * h);
                for (int r = 0; r < 3; ++r) Hfd[3 * r + k] = (gp[3 * j + r] - gm[3 * j + r]) / (2 * h);
                /* the other joints' gradients do not move: the Hessian is block diagonal */
                for (int i = 0; i < 3 * NJ; ++i)
                    if (i / 3 != j) worst_off = fmax(worst_off, fabs(gp[i] - gm[i]));
            }
            if (!same && d.mesh) continue;
            worst_g = fmax(worst_g, cs_test_rel_err(gfd, grad + 3 * j, 3, 1e-3 * gmax));
            worst_h = fmax(worst_h, cs_test_rel_err(Hfd, hess + 9 * j, 9, 1e-3 * hmax));
            ++tested;
            ++by_feature[code % 3];
        }
        const char *names[3] = {"surface + positions", "positions only", "surface only"};
        char label[96];
        printf("    %s: %d of %d joints tested (%d closest to a face, %d to an edge, %d to a vertex)\n", names[which],
               tested, NJ, by_feature[0], by_feature[1], by_feature[2]);
        assert_true(tested > NJ * 9 / 10 && by_feature[0] > 10 && by_feature[1] > 10 && by_feature[2] > 10);
        /* the difference of T over 2h carries T's rounding, ε T / h ~ 1e-12, against joint
         * gradients down to 1e-5 */
        snprintf(label, sizeof label, "%s: gradient", names[which]);
        CS_CHECK_REL(label, worst_g, 5e-8);
        snprintf(label, sizeof label, "%s: Hessian blocks", names[which]);
        CS_CHECK_REL(label, worst_h, 1e-10);
        assert_true(worst_off == 0);
        cs_target_destroy(&t);
    }
    fixture_free(&f);
}

/* Without a mesh the target is another linkage's joints: T = w_T/(2 l0²) Σ Wt_j ‖x_j − x̂_j‖²,
 * the Hessian w_T/l0² Wt_j I, the deviations the distances to x̂. Uniform weights are 1/n. */
static void target_without_mesh_fits_positions(void **state)
{
    (void)state;
    double x[] = {0, 0, 0, 1, 0, 0}, xt[] = {0, 0, 1, 1, 2, 0};
    cs_target_def d = cs_target_def_default();
    d.length_scale = 2, d.njoints = 2, d.positions = xt;
    cs_target *t = make_target(&d);
    assert_null(cs_target_surface_weights(t));
    double v, g[6], H[18], dev[2];
    assert_int_equal(cs_target_eval(t, x, &v, g, H, NULL), CS_OK);
    /* 1/(2·4) (½·1 + ½·4) = 5/16 */
    assert_true(v == 5.0 / 16);
    assert_true(g[2] == -1.0 / 8 && g[4] == -2.0 / 8 && g[0] == 0);
    assert_true(H[0] == 1.0 / 8 && H[4] == 1.0 / 8 && H[1] == 0 && H[9 + 8] == 1.0 / 8);
    assert_int_equal(cs_target_deviations(t, x, dev, NULL), CS_OK);
    assert_true(dev[0] == 1 && dev[1] == 2);
    assert_int_equal(cs_target_eval(t, x, NULL, NULL, NULL, NULL), CS_OK);
    cs_target_destroy(&t);
}

static void expect_refused(const cs_target_def *d, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_target *t = cs_target_create(d, &err);
    assert_null(t);
    assert_int_equal(err.status, CS_ERR_INVALID);
    printf("    refused: %s\n", err.message);
    assert_string_equal(err.message, message);
}

/* Every field is checked, and joints that are not finite are refused at evaluation. */
static void target_definitions_are_checked(void **state)
{
    (void)state;
    fixture f;
    fixture_make(&f);
    expect_refused(NULL, "target: the definition is NULL");
    cs_target_def d = cs_target_def_default();
    d.mesh = f.mesh, d.njoints = NJ;
    expect_refused(&d, "target: length_scale = 0 must be a positive length (the deployed bounding-box diagonal)");
    d.length_scale = NAN;
    expect_refused(&d, "target: length_scale = nan must be a positive length (the deployed bounding-box diagonal)");
    d.length_scale = 1, d.weight = -1;
    expect_refused(&d, "target: weight = -1 must be finite and non-negative");
    d.weight = 1e160;
    expect_refused(&d, "target: weight / length_scale^2 = 1e+160 / 1^2 is out of range");
    d.weight = 1, d.njoints = 0;
    expect_refused(&d, "target: njoints = 0 must be positive");
    d.njoints = NJ, d.mesh = NULL;
    expect_refused(&d, "target: needs a mesh, target positions or both");
    d.surface_weights = f.ws, d.positions = f.targets;
    expect_refused(&d, "target: surface_weights are given without a mesh");
    d.surface_weights = NULL, d.positions = NULL, d.mesh = f.mesh, d.position_weights = f.wt;
    expect_refused(&d, "target: position_weights are given without target positions");
    d.position_weights = NULL, d.surface_weights = f.ws;
    f.ws[3] = -0.5;
    expect_refused(&d, "target: surface_weights[3] = -0.5 must be finite and non-negative");
    f.ws[3] = INFINITY;
    expect_refused(&d, "target: surface_weights[3] = inf must be finite and non-negative");
    double zero[NJ] = {0};
    d.surface_weights = zero;
    expect_refused(&d, "target: surface_weights must have a positive finite sum (it is 0)");
    d.surface_weights = NULL, d.positions = f.targets;
    f.targets[3 * 7 + 1] = NAN;
    expect_refused(&d, "target: positions of joint 7 are not finite or beyond 1e150");
    f.targets[3 * 7 + 1] = 0;
    /* a valid one; a joint that is not finite */
    cs_target *t = make_target(&d);
    cs_error err;
    double v;
    f.joints[3 * 11 + 2] = NAN;
    assert_int_equal(cs_target_eval(t, f.joints, &v, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    refused: %s\n", err.message);
    assert_string_equal(err.message, "target: joint 11 at (0.58518, 0.0870637, nan) is not finite or beyond 1e150");
    double dev[NJ];
    assert_int_equal(cs_target_deviations(t, f.joints, dev, &err), CS_ERR_INVALID);
    cs_target_destroy(&t);
    fixture_free(&f);
}

/* Creation survives each allocation failing; evaluation allocates nothing, and its cost per joint
 * is printed (a Newton solve evaluates it thousands of times). */
static void target_allocation_and_cost(void **state)
{
    (void)state;
    fixture f;
    fixture_make(&f);
    cs_target_def d = cs_target_def_default();
    d.length_scale = 1, d.njoints = NJ, d.mesh = f.mesh, d.positions = f.targets;
    cs_alloc_stats s0 = cs_alloc_stats_get();
    test_alloc_install();
    test_alloc_fail_at(0);
    cs_target *t = make_target(&d);
    long n = test_alloc_calls();
    cs_target_destroy(&t);
    for (long k = 1; k <= n; ++k) {
        test_alloc_fail_at(k);
        cs_error err;
        t = cs_target_create(&d, &err);
        assert_null(t);
        assert_int_equal(err.status, CS_ERR_NOMEM);
        assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
    }
    test_alloc_uninstall();
    t = make_target(&d);
    static double grad[3 * NJ], hess[9 * NJ];
    uint64_t calls = cs_alloc_stats_get().calls;
    double t0 = cs_clock_seconds(), v;
    int reps = 200;
    for (int r = 0; r < reps; ++r) assert_int_equal(cs_target_eval(t, f.joints, &v, grad, hess, NULL), CS_OK);
    double dt = cs_clock_seconds() - t0;
    assert_true(cs_alloc_stats_get().calls == calls);
    printf("    %ld allocations at creation; evaluation with gradient and Hessian: %.3g us per joint, no allocation\n",
           n, 1e6 * dt / (reps * NJ));
    cs_target_destroy(&t);
    fixture_free(&f);
}

/* As a linkage's joint potential: the callback adds its gradient and sets its blocks, and a
 * linkage with it set has T added to its energy and T's gradient added at the joint positions. */
static void target_as_joint_potential(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *file = cs_linkage_file_load("examples/linkages/fan_grid.json", &err);
    if (!file) fail_msg("%s", err.message);
    cs_linkage *lk = cs_linkage_file_create(file, &err);
    if (!lk) fail_msg("%s", err.message);
    int64_t nj = cs_linkage_njoints(lk), nq = cs_linkage_nvars(lk);
    const double *q = cs_linkage_state(lk);
    double *x = cs_malloc(sizeof(double) * 3 * (size_t)nj), *xt = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    for (int64_t j = 0; j < nj; ++j)
        for (int k = 0; k < 3; ++k) x[3 * j + k] = q[cs_linkage_joint_var(lk, j) + k], xt[3 * j + k] = x[3 * j + k] + 0.01 * (k + 1);
    /* a plane 5 cm above the flat linkage, and the joints moved */
    double lo[3] = {INFINITY, INFINITY, 0}, hi[3] = {-INFINITY, -INFINITY, 0};
    for (int64_t j = 0; j < nj; ++j)
        for (int k = 0; k < 2; ++k) lo[k] = fmin(lo[k], x[3 * j + k]), hi[k] = fmax(hi[k], x[3 * j + k]);
    double pv[] = {lo[0] - 1, lo[1] - 1, 0.05, hi[0] + 1, lo[1] - 1, 0.05, hi[0] + 1, hi[1] + 1, 0.05, lo[0] - 1, hi[1] + 1, 0.05};
    int64_t pt[] = {0, 1, 2, 0, 2, 3};
    cs_trimesh_def md = cs_trimesh_def_default();
    md.nvertices = 4, md.vertices = pv, md.ntriangles = 2, md.triangles = pt;
    cs_trimesh *plane = cs_trimesh_create(&md, &err);
    assert_non_null(plane);
    cs_target_def d = cs_target_def_default();
    d.length_scale = 1, d.njoints = nj, d.mesh = plane, d.positions = xt;
    cs_target *t = make_target(&d);
    /* the callback: gradient added, blocks set */
    double *g = cs_malloc(sizeof(double) * 3 * (size_t)nj), *g0 = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    double *h = cs_malloc(sizeof(double) * 9 * (size_t)nj), e, v;
    for (int64_t i = 0; i < 3 * nj; ++i) g[i] = 1;
    for (int64_t i = 0; i < 9 * nj; ++i) h[i] = 7;
    cs_joint_potential pot = cs_target_joint_potential(t);
    assert_int_equal(pot.eval(pot.ctx, x, &e, g, h, NULL), CS_OK);
    assert_int_equal(cs_target_eval(t, x, &v, g0, NULL, NULL), CS_OK);
    assert_true(e == v);
    for (int64_t j = 0; j < nj; ++j) {
        for (int k = 0; k < 3; ++k) assert_true(g[3 * j + k] == 1 + g0[3 * j + k]);
        /* n nᵀ of the plane (z) plus the position term's I, each with weight 1/nj */
        assert_true(fabs(h[9 * j + 8] - 2.0 / (double)nj) < 1e-15 && fabs(h[9 * j] - 1.0 / (double)nj) < 1e-15);
    }
    /* through the linkage */
    double *ga = cs_malloc(sizeof(double) * (size_t)nq), *gb = cs_malloc(sizeof(double) * (size_t)nq);
    double ea = cs_linkage_energy(lk, q, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q, ga, &err), CS_OK);
    assert_int_equal(cs_linkage_set_joint_potential(lk, &pot, &err), CS_OK);
    double eb = cs_linkage_energy(lk, q, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q, gb, &err), CS_OK);
    printf("    fan_grid (%lld joints): E %.6g J, with the target %.6g J (T = %.6g)\n", (long long)nj, ea, eb, v);
    CS_CHECK_REL("linkage energy gains T", fabs((eb - ea) - v) / v, 1e-12);
    double worst = 0;
    for (int64_t j = 0; j < nj; ++j)
        for (int k = 0; k < 3; ++k) {
            int64_t i = cs_linkage_joint_var(lk, j) + k;
            worst = fmax(worst, fabs((gb[i] - ga[i]) - g0[3 * j + k]));
        }
    CS_CHECK_REL("linkage gradient gains T's gradient (absolute)", worst, 1e-15);
    assert_int_equal(cs_linkage_set_joint_potential(lk, NULL, &err), CS_OK);
    cs_free(x), cs_free(xt), cs_free(g), cs_free(g0), cs_free(h), cs_free(ga), cs_free(gb);
    cs_target_destroy(&t);
    cs_trimesh_destroy(&plane);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&file);
}

int test_target_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(target_value_follows_the_formula),
        cmocka_unit_test(target_derivatives_match_finite_differences),
        cmocka_unit_test(target_without_mesh_fits_positions),
        cmocka_unit_test(target_definitions_are_checked),
        cmocka_unit_test(target_allocation_and_cost),
        cmocka_unit_test(target_as_joint_potential),
    };
    return cmocka_run_group_tests_name("target", tests, NULL, NULL);
}
