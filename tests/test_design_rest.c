/* Tests of the design rest map q ↦ (segment rod rest parameters, flat joint positions)
 * (src/design/rest_map.c): equality with the rods cs_linkage_create builds from the same design,
 * the planar curvature formula κ̄ = (2 tan(φ/2), 0), JVP / VJP against central differences and
 * the adjoint identity, and the length check. Designs: random 3×3 grids with free stubs and
 * random offsets (tests/design_grid.h), and a perturbed annulus of closed rings. */
#include <stdlib.h>
#include <string.h>

#include "test_util.h"
#include "design_grid.h"

#include "cshell/design.h"
#include "cshell/design_family.h"
#include "cshell/linkage.h"
#include "cshell/rod.h"

/* Grid designs (tests/design_grid.h), 3 x 3, with stubs on family B or not. */
typedef cs_test_design_grid grid_design;

static void grid_build(double offset, int64_t k, int64_t N, int64_t oversample, bool stubs_b, uint64_t seed,
                       grid_design *g)
{
    cs_test_design_grid_def gd = cs_test_design_grid_def_default();
    gd.offset = offset, gd.stubs_b = stubs_b, gd.seed = seed;
    gd.options.control_points = k, gd.options.edges_per_segment = N, gd.options.oversample = oversample;
    cs_test_design_grid_build(&gd, g);
}

static double dot(const double *a, const double *b, int64_t n)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += a[i] * b[i];
    return s;
}

typedef struct trial_opt {
    int64_t k, N, oversample;
    double offset;
    bool stub_b;
} trial_opt;

static const trial_opt trials[] = {
    {1, 10, 1, 0.15, true}, {2, 10, 1, 0.15, true}, {1, 8, 3, 0.2, true}, {3, 12, 2, 0.1, true}, {1, 10, 2, 0.15, false},
};
enum { NTRIALS = sizeof trials / sizeof trials[0] };

/* One design's r(q) against the linkage's rods and joint positions: the worst errors so far in
 * worst (lengths, curvatures, twists, joint positions, the planar formula). */
static void match_linkage(cs_design *d, const double *q0, int64_t N, double worst[5])
{
    cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    int64_t n = cs_design_rest_nparams(d, N), np = 5 * N - 3;
    double *r = cs_malloc(sizeof(double) * (size_t)n);
    cs_error err;
    if (cs_design_rest_params(d, q0, n, r, &err) != CS_OK) fail_msg("rest_params: %s", err.message);
    cs_design_linkage dl;
    if (cs_design_to_linkage_def(d, q0, &pr, &dl, &err) != CS_OK) fail_msg("to_linkage_def: %s", err.message);
    cs_linkage *lk = cs_linkage_create(&dl.def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    int64_t ns = cs_linkage_nsegments(lk);
    assert_int_equal(ns, cs_design_nsegments(d));
    double *p = cs_malloc(sizeof(double) * (size_t)np), *x = NULL;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        assert_int_equal(cs_rod_nparams(rod), np);
        cs_rod_params_get(rod, p);
        const double *a = r + np * s;
        worst[0] = fmax(worst[0], cs_test_rel_err(a, p, (size_t)N, 1e-300));
        worst[1] = fmax(worst[1], cs_test_rel_err(a + N, p + N, 2 * (size_t)(N - 1), 1e-12));
        for (int64_t i = 0; i < N - 1; ++i) worst[2] = fmax(worst[2], fabs(a[3 * N - 2 + i] - p[3 * N - 2 + i]));
        for (int64_t j = 0; j < N; ++j) assert_true(a[4 * N - 3 + j] == p[4 * N - 3 + j]);
        /* the planar formula against the rod's own rest polyline */
        x = cs_realloc(x, sizeof(double) * (size_t)cs_rod_nvars(rod));
        cs_rod_rest_state(rod, x);
        for (int64_t i = 1; i < N; ++i) {
            const double *v0 = x + 3 * (i - 1), *v1 = x + 3 * i, *v2 = x + 3 * (i + 1);
            double e0[2] = {v1[0] - v0[0], v1[1] - v0[1]}, e1[2] = {v2[0] - v1[0], v2[1] - v1[1]};
            double phi = atan2(e0[0] * e1[1] - e0[1] * e1[0], e0[0] * e1[0] + e0[1] * e1[1]);
            double kref = 2 * tan(0.5 * phi);
            worst[4] = fmax(worst[4], fabs(p[N + 2 * (i - 1)] - kref) / fmax(fabs(kref), 1e-3));
            worst[4] = fmax(worst[4], fabs(p[N + 2 * (i - 1) + 1]) / 1e-3);
        }
    }
    const double *jp = r + np * ns;
    worst[3] = fmax(worst[3], cs_test_rel_err(jp, dl.def.joint_positions, 3 * (size_t)dl.def.njoints, 1e-12));
    printf("    %lld segments, %lld params\n", (long long)ns, (long long)n);
    cs_free(p), cs_free(x), cs_free(r);
    cs_linkage_destroy(&lk);
    cs_design_linkage_free(&dl);
}

/* A closed-ring annulus (cs_layout_annulus, closed: every ring a closed curve) with its nodes and
 * offsets perturbed (seeded), as a design: its first nodes' joint edges are shared by the rings'
 * first and last segments. */
static cs_design *closed_annulus(int64_t N, uint64_t seed, double **q)
{
    cs_annulus_def ad = cs_annulus_def_default();
    ad.nangular = 5, ad.nrings = 2, ad.closed = true, ad.control_points = 2;
    cs_layout L;
    cs_error err;
    if (cs_layout_annulus(&ad, &L, &err) != CS_OK) fail_msg("annulus: %s", err.message);
    cs_design_def dd = cs_design_def_default();
    dd.edges_per_segment = N;
    dd = cs_layout_design_def(&L, &dd);
    cs_design *d = cs_design_create(&dd, &err);
    if (!d) fail_msg("design: %s", err.message);
    assert_true(cs_design_curve_closed(d, 0) && cs_design_curve_closed(d, 1));
    int64_t nq = cs_design_nvars(d);
    *q = cs_malloc(sizeof(double) * (size_t)nq);
    cs_layout_q(&L, *q);
    cs_test_rng rng = {seed};
    for (int64_t i = 0; i < nq; ++i) (*q)[i] += cs_test_uniform(&rng, -0.03, 0.03);
    cs_layout_free(&L);
    return d;
}

/* r(q) equals the linkage's own rod parameters and joint positions; κ̄ = (2 tan(φ/2), 0); grids and a
 * closed-ring annulus. */
static void design_rest_matches_linkage(void **state)
{
    (void)state;
    double worst[5] = {0, 0, 0, 0, 0};
    for (int tr = 0; tr < NTRIALS; ++tr) {
        const trial_opt *o = &trials[tr];
        grid_design g;
        grid_build(o->offset, o->k, o->N, o->oversample, o->stub_b, 500 + (uint64_t)tr, &g);
        printf("    trial %d (k %lld, N %lld, oversample %lld, %s):", tr, (long long)o->k, (long long)g.N,
               (long long)o->oversample, o->stub_b ? "stubs" : "B rods end at joints");
        match_linkage(g.d, g.q, g.N, worst);
        cs_test_design_grid_free(&g);
    }
    double *q;
    cs_design *d = closed_annulus(8, 510, &q);
    printf("    closed-ring annulus (k 2, N 8):");
    match_linkage(d, q, 8, worst);
    cs_design_destroy(&d), cs_free(q);
    CS_CHECK_REL("rest lengths vs linkage rods", worst[0], 1e-12);
    CS_CHECK_REL("rest curvatures vs linkage rods", worst[1], 1e-12);
    CS_CHECK_REL("rest twists vs linkage rods (abs., rad)", worst[2], 1e-12);
    CS_CHECK_REL("joint positions vs linkage def", worst[3], 0);
    CS_CHECK_REL("rod kappa vs (2 tan(phi/2), 0)", worst[4], 1e-12);
}

/* One design's JVP against central differences (random directions and every column), VJP against
 * differences of w.r and against the JVP (adjoint identity). */
static void rest_fd(cs_design *d, const double *q0, int64_t N, cs_test_rng *rng, const char *name)
{
    const double h = 1e-6;
    int64_t n = cs_design_rest_nparams(d, N), nq = cs_design_nvars(d);
    double *q = cs_malloc(sizeof(double) * (size_t)nq), *dq = cs_malloc(sizeof(double) * (size_t)nq);
    double *gq = cs_malloc(sizeof(double) * (size_t)nq);
    double *rp = cs_malloc(sizeof(double) * (size_t)n), *rm = cs_malloc(sizeof(double) * (size_t)n);
    double *dr = cs_malloc(sizeof(double) * (size_t)n), *fd = cs_malloc(sizeof(double) * (size_t)n);
    double *w = cs_malloc(sizeof(double) * (size_t)n);
    double jvp_err = 0, vjp_err = 0, adj_err = 0, col_err = 0;
    for (int t = 0; t < 4; ++t) {
        for (int64_t i = 0; i < nq; ++i) dq[i] = cs_test_uniform(rng, -1, 1);
        for (int64_t i = 0; i < n; ++i) w[i] = cs_test_uniform(rng, -1, 1);
        assert_int_equal(cs_design_rest_jvp(d, q0, dq, n, dr, NULL), CS_OK);
        assert_int_equal(cs_design_rest_vjp(d, q0, w, n, gq, NULL), CS_OK);
        for (int sgn = 0; sgn < 2; ++sgn) {
            for (int64_t i = 0; i < nq; ++i) q[i] = q0[i] + (sgn ? -h : h) * dq[i];
            assert_int_equal(cs_design_rest_params(d, q, n, sgn ? rm : rp, NULL), CS_OK);
        }
        for (int64_t i = 0; i < n; ++i) fd[i] = (rp[i] - rm[i]) / (2 * h);
        jvp_err = fmax(jvp_err, cs_test_rel_err(dr, fd, (size_t)n, 1e-12));
        double lhs = dot(w, dr, n), rhs = dot(gq, dq, nq), fdw = dot(w, fd, n);
        double scale = sqrt(dot(w, w, n) * dot(dr, dr, n));
        adj_err = fmax(adj_err, fabs(lhs - rhs) / scale);
        vjp_err = fmax(vjp_err, fabs(rhs - fdw) / scale);
    }
    for (int64_t v = 0; v < nq; ++v) {
        memset(dq, 0, sizeof(double) * (size_t)nq), dq[v] = 1;
        assert_int_equal(cs_design_rest_jvp(d, q0, dq, n, dr, NULL), CS_OK);
        for (int sgn = 0; sgn < 2; ++sgn) {
            memcpy(q, q0, sizeof(double) * (size_t)nq), q[v] += sgn ? -h : h;
            assert_int_equal(cs_design_rest_params(d, q, n, sgn ? rm : rp, NULL), CS_OK);
        }
        for (int64_t i = 0; i < n; ++i) fd[i] = (rp[i] - rm[i]) / (2 * h);
        col_err = fmax(col_err, cs_test_rel_err(dr, fd, (size_t)n, 1e-8));
    }
    char label[112];
    printf("    %s (%lld vars, %lld outputs), h = %.0e\n", name, (long long)nq, (long long)n, h);
    snprintf(label, sizeof label, "%s: JVP vs central diff. (random dirs)", name);
    CS_CHECK_REL(label, jvp_err, 5e-8);
    snprintf(label, sizeof label, "%s: JVP columns vs central diff.", name);
    CS_CHECK_REL(label, col_err, 5e-7);
    snprintf(label, sizeof label, "%s: VJP vs central diff. of w.r", name);
    CS_CHECK_REL(label, vjp_err, 3e-9);
    snprintf(label, sizeof label, "%s: adjoint identity w.(J dq) = (J^T w).dq", name);
    CS_CHECK_REL(label, adj_err, 1e-13);
    cs_free(q), cs_free(dq), cs_free(gq), cs_free(rp), cs_free(rm), cs_free(dr), cs_free(fd), cs_free(w);
}

static void design_rest_jvp_vjp_fd(void **state)
{
    (void)state;
    cs_test_rng rng = {777};
    for (int tr = 0; tr < NTRIALS; ++tr) {
        const trial_opt *o = &trials[tr];
        grid_design g;
        grid_build(o->offset, o->k, o->N, o->oversample, o->stub_b, 600 + (uint64_t)tr, &g);
        char name[96];
        snprintf(name, sizeof name, "trial %d (k %lld, N %lld, oversample %lld)", tr, (long long)o->k, (long long)o->N,
                 (long long)o->oversample);
        rest_fd(g.d, g.q, g.N, &rng, name);
        cs_test_design_grid_free(&g);
    }
    double *q;
    cs_design *d = closed_annulus(8, 610, &q);
    rest_fd(d, q, 8, &rng, "closed-ring annulus (k 2, N 8)");
    cs_design_destroy(&d), cs_free(q);
}

/* A wrong length and a NULL output are refused. */
static void design_rest_invalid_input(void **state)
{
    (void)state;
    grid_design g;
    grid_build(0.15, 1, 10, 1, true, 42, &g);
    int64_t n = cs_design_rest_nparams(g.d, 10);
    assert_int_equal(n, cs_design_nsegments(g.d) * 47 + 3 * 9);
    double *r = cs_malloc(sizeof(double) * (size_t)n);
    cs_error err;
    assert_int_equal(cs_design_rest_params(g.d, g.q, n - 1, r, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "expected"));
    assert_int_equal(cs_design_rest_params(g.d, g.q, n, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_design_rest_params(g.d, g.q, n, r, &err), CS_OK);
    cs_free(r);
    cs_test_design_grid_free(&g);
}

int test_design_rest_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_rest_matches_linkage),
        cmocka_unit_test(design_rest_jvp_vjp_fd),
        cmocka_unit_test(design_rest_invalid_input),
    };
    return cmocka_run_group_tests_name("design_rest", tests, NULL, NULL);
}
