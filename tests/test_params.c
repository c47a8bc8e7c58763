/* Derivatives with respect to rest parameters: the rod's ∂E/∂p against central differences of the
 * energy in p (each term alone and all together), and the linkage's parameter view (get/set round
 * trip), its ∂E/∂p, and its mixed derivative ∂²E/∂q∂p as JVP (against central differences of the
 * gradient in p) and VJP (adjoint of the JVP), in plain and average-angle variables. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/linkage.h"
#include "cshell/rod.h"
#include "geom/vec3.h"

static const struct {
    unsigned mask;
    const char *name;
} TERMS[] = {{CS_ROD_STRETCH, "stretch"}, {CS_ROD_BEND, "bend"}, {CS_ROD_TWIST, "twist"}, {CS_ROD_ALL, "all"}};

/* A curved, twisted rod (noisy helix, coupled anisotropic bending) away from rest, with random
 * rest-length and section-scale changes so that every parameter matters. */
static cs_rod *random_rod(cs_test_rng *rng, int64_t nv, double **x_out)
{
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)nv), *twist = cs_malloc(sizeof(double) * (size_t)nv);
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)nv);
    for (int64_t k = 0; k < nv; ++k) {
        double s = 0.6 * (double)k;
        v3_set(pts + 3 * k, cos(s) + cs_test_uniform(rng, -0.1, 0.1), sin(s), 0.3 * s);
        twist[k] = cs_test_uniform(rng, -0.3, 0.3);
        props[k] = (cs_rod_edge_props){cs_test_uniform(rng, 1, 3),
                                       {cs_test_uniform(rng, 0.5, 2), cs_test_uniform(rng, -0.3, 0.3),
                                        cs_test_uniform(rng, 0.5, 2)},
                                       cs_test_uniform(rng, 0.5, 2),
                                       1};
    }
    cs_rod_def def = cs_rod_def_default();
    def.nv = nv, def.rest_points = pts, def.props = props, def.rest_twist = twist;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    cs_free(pts), cs_free(twist), cs_free(props);
    int64_t n = cs_rod_nvars(rod), np = cs_rod_nparams(rod);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *p = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_rest_state(rod, x);
    for (int64_t k = 0; k < n; ++k) x[k] += cs_test_uniform(rng, -0.15, 0.15);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    cs_rod_params_get(rod, p);
    for (int64_t k = 0; k < np; ++k) p[k] *= cs_test_uniform(rng, 0.9, 1.1);
    assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
    cs_free(p);
    *x_out = x;
    return rod;
}

static double rod_energy_at(cs_rod *rod, const double *x, const double *p)
{
    assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
    return cs_rod_energy(rod, x, NULL);
}

static void rod_param_gradient_matches_finite_differences(void **state)
{
    (void)state;
    cs_test_rng rng = {2024};
    double *x;
    cs_rod *rod = random_rod(&rng, 9, &x);
    int64_t np = cs_rod_nparams(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *pt = cs_malloc(sizeof(double) * (size_t)np);
    double *g = cs_malloc(sizeof(double) * (size_t)np), *fd = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_params_get(rod, p);
    for (size_t t = 0; t < sizeof TERMS / sizeof TERMS[0]; ++t) {
        cs_rod_set_terms(rod, TERMS[t].mask);
        memset(g, 0, sizeof(double) * (size_t)np);
        assert_true(cs_rod_param_gradient_add(rod, x, g));
        const double h = 1e-6;
        for (int64_t k = 0; k < np; ++k) {
            memcpy(pt, p, sizeof(double) * (size_t)np);
            pt[k] = p[k] + h;
            double ep = rod_energy_at(rod, x, pt);
            pt[k] = p[k] - h;
            fd[k] = (ep - rod_energy_at(rod, x, pt)) / (2 * h);
        }
        assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
        char label[64];
        snprintf(label, sizeof label, "rod dE/dp %s", TERMS[t].name);
        CS_CHECK_REL(label, cs_test_rel_err(g, fd, (size_t)np, 1e-10), 1e-8);
    }
    cs_free(p), cs_free(pt), cs_free(g), cs_free(fd), cs_free(x);
    cs_rod_destroy(&rod);
}

/* The Hessian in the rest parameters against central differences of dE/dp along random directions. */
static void rod_param_hessian_matches_finite_differences(void **state)
{
    (void)state;
    cs_test_rng rng = {77};
    double *x;
    cs_rod *rod = random_rod(&rng, 9, &x);
    int64_t np = cs_rod_nparams(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *pt = cs_malloc(sizeof(double) * (size_t)np);
    double *dp = cs_malloc(sizeof(double) * (size_t)np), *hv = cs_malloc(sizeof(double) * (size_t)np);
    double *g0 = cs_malloc(sizeof(double) * (size_t)np), *g1 = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_params_get(rod, p);
    for (size_t t = 0; t < sizeof TERMS / sizeof TERMS[0]; ++t) {
        cs_rod_set_terms(rod, TERMS[t].mask);
        for (int64_t k = 0; k < np; ++k) dp[k] = cs_test_uniform(&rng, -1, 1) * (fabs(p[k]) + 0.05);
        memset(hv, 0, sizeof(double) * (size_t)np);
        assert_true(cs_rod_param_hvp(rod, x, dp, hv));
        const double h = 1e-6;
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < np; ++k) pt[k] = p[k] + (side ? -h : h) * dp[k];
            assert_int_equal(cs_rod_params_set(rod, pt, NULL), CS_OK);
            double *g = side ? g1 : g0;
            memset(g, 0, sizeof(double) * (size_t)np);
            assert_true(cs_rod_param_gradient_add(rod, x, g));
        }
        assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
        for (int64_t k = 0; k < np; ++k) g0[k] = (g0[k] - g1[k]) / (2 * h);
        char label[64];
        snprintf(label, sizeof label, "rod d2E/dp2 . dp %s", TERMS[t].name);
        CS_CHECK_REL(label, cs_test_rel_err(hv, g0, (size_t)np, 1e-12), 1e-8);
    }
    cs_free(p), cs_free(pt), cs_free(dp), cs_free(hv), cs_free(g0), cs_free(g1), cs_free(x);
    cs_rod_destroy(&rod);
}

/* ---------------------------------------------------------------------------------- */
/* Linkage: a 3 x 3 grid of curved segments with free ends, deformed and accepted. */

static cs_linkage *curved_grid(bool average, cs_test_rng *rng)
{
    enum { NA = 3 };
    double pos[3 * NA * NA];
    for (int i = 0; i < NA; ++i)
        for (int j = 0; j < NA; ++j) v3_set(pos + 3 * (NA * i + j), 0.1 * j + 0.02 * i, 0.1 * i, 0);
    cs_linkage_segment_def segs[2 * NA * (NA + 1)];
    double bows[2 * NA * (NA + 1)][9];
    int ns = 0;
    for (int fam = 0; fam < 2; ++fam)
        for (int r = 0; r < NA; ++r)
            for (int k = -1; k < NA; ++k) {
                cs_linkage_segment_def sd = cs_linkage_segment_def_default();
                int a = fam == 0 ? NA * r + k : NA * k + r, b = fam == 0 ? NA * r + k + 1 : NA * (k + 1) + r;
                sd.joint_start = k >= 0 ? a : -1;
                sd.joint_end = k + 1 < NA ? b : -1;
                const double *pb = pos + 3 * (k + 1 < NA ? b : a), *pa = pos + 3 * (k >= 0 ? a : b);
                double dir[3] = {fam == 0 ? 0.05 : 0.01, fam == 0 ? 0 : 0.05, 0};
                if (k < 0) v3_axpy(pb, -1, dir, sd.free_start), pa = sd.free_start;
                if (k + 1 >= NA) v3_axpy(pa, 1, dir, sd.free_end), pb = sd.free_end;
                /* A bowed rest curve through a midpoint off the chord. */
                double *c = bows[ns];
                v3_copy(pa, c), v3_copy(pb, c + 6);
                for (int d = 0; d < 3; ++d) c[3 + d] = 0.5 * (pa[d] + pb[d]);
                c[3 + (fam == 0 ? 1 : 0)] += 0.006 * (fam == 0 ? 1 : -1);
                sd.npoints = 3, sd.points = c;
                sd.props = (cs_rod_edge_props){1e3, {2e-3, 1e-4, 5e-3}, 1e-3, 0};
                sd.rod = fam * NA + r;
                segs[ns++] = sd;
            }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = NA * NA, def.joint_positions = pos, def.nsegments = ns, def.segments = segs;
    def.edges_per_segment = 6, def.pin_joint = 4, def.average_angle = average;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) fail_msg("%s", err.message);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    for (int64_t i = 0; i < n; ++i) q[i] += cs_test_uniform(rng, -2e-3, 2e-3);
    for (int64_t j = 0; j < NA * NA; ++j) q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_ALPHA] += 0.05;
    assert_int_equal(cs_linkage_set_state(lk, q, &err), CS_OK);
    /* Random rest changes so that the rest lengths, curvatures, twists and scales all matter. */
    int64_t np = cs_linkage_nparams(lk);
    double *p = cs_malloc(sizeof(double) * (size_t)np);
    cs_linkage_params_get(lk, p);
    for (int64_t k = 0; k < np; ++k) p[k] = p[k] * cs_test_uniform(rng, 0.95, 1.05) + cs_test_uniform(rng, -1e-3, 1e-3);
    assert_int_equal(cs_linkage_params_set(lk, p, &err), CS_OK);
    cs_free(p), cs_free(q);
    return lk;
}

static void linkage_params_round_trip(void **state)
{
    (void)state;
    cs_test_rng rng = {99};
    cs_linkage *lk = curved_grid(false, &rng);
    int64_t np = cs_linkage_nparams(lk), off = 0;
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) off += cs_rod_nparams(cs_linkage_segment_rod(lk, s));
    assert_int_equal(np, off);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *r = cs_malloc(sizeof(double) * (size_t)np);
    cs_linkage_params_get(lk, p);
    assert_int_equal(cs_linkage_params_set(lk, p, NULL), CS_OK);
    cs_linkage_params_get(lk, r);
    assert_memory_equal(p, r, sizeof(double) * (size_t)np);
    /* A non-positive rest length is refused by segment, and nothing changes. */
    p[cs_rod_nparams(cs_linkage_segment_rod(lk, 0)) + 2] = -1;
    cs_error err;
    assert_int_equal(cs_linkage_params_set(lk, p, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "segment 1"));
    cs_linkage_params_get(lk, p);
    assert_memory_equal(p, r, sizeof(double) * (size_t)np);
    cs_free(p), cs_free(r);
    cs_linkage_destroy(&lk);
}

static void linkage_param_derivatives_match_finite_differences(void **state)
{
    (void)state;
    for (int mode = 0; mode < 2; ++mode) {
        cs_test_rng rng = {31 + (uint64_t)mode};
        cs_linkage *lk = curved_grid(mode == 1, &rng);
        int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk);
        const double *q = cs_linkage_state(lk);
        double *p = cs_malloc(sizeof(double) * (size_t)np), *pt = cs_malloc(sizeof(double) * (size_t)np);
        double *gp = cs_malloc(sizeof(double) * (size_t)np), *fd = cs_malloc(sizeof(double) * (size_t)np);
        double *dp = cs_malloc(sizeof(double) * (size_t)np), *vj = cs_malloc(sizeof(double) * (size_t)np);
        double *w = cs_malloc(sizeof(double) * (size_t)n), *jv = cs_malloc(sizeof(double) * (size_t)n);
        double *g0 = cs_malloc(sizeof(double) * (size_t)n), *g1 = cs_malloc(sizeof(double) * (size_t)n);
        cs_error err;
        cs_linkage_params_get(lk, p);
        assert_int_equal(cs_linkage_param_gradient(lk, q, gp, &err), CS_OK);
        const double h = 1e-7;
        for (int64_t k = 0; k < np; ++k) {
            memcpy(pt, p, sizeof(double) * (size_t)np);
            pt[k] += h;
            assert_int_equal(cs_linkage_params_set(lk, pt, NULL), CS_OK);
            double ep = cs_linkage_energy(lk, q, NULL);
            pt[k] -= 2 * h;
            assert_int_equal(cs_linkage_params_set(lk, pt, NULL), CS_OK);
            fd[k] = (ep - cs_linkage_energy(lk, q, NULL)) / (2 * h);
        }
        assert_int_equal(cs_linkage_params_set(lk, p, NULL), CS_OK);
        CS_CHECK_REL(mode ? "linkage dE/dp (average angle)" : "linkage dE/dp", cs_test_rel_err(gp, fd, (size_t)np, 1e-12),
                     1e-8);
        /* JVP against central differences of the gradient along dp. */
        for (int64_t k = 0; k < np; ++k) dp[k] = cs_test_uniform(&rng, -1, 1) * (fabs(p[k]) + 1e-3);
        for (int64_t k = 0; k < n; ++k) w[k] = cs_test_uniform(&rng, -1, 1);
        assert_int_equal(cs_linkage_mixed_jvp(lk, q, dp, jv, &err), CS_OK);
        assert_int_equal(cs_linkage_mixed_vjp(lk, q, w, vj, &err), CS_OK);
        const double t = 1e-6;
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < np; ++k) pt[k] = p[k] + (side ? -t : t) * dp[k];
            assert_int_equal(cs_linkage_params_set(lk, pt, NULL), CS_OK);
            assert_int_equal(cs_linkage_gradient(lk, q, side ? g1 : g0, &err), CS_OK);
        }
        assert_int_equal(cs_linkage_params_set(lk, p, NULL), CS_OK);
        for (int64_t k = 0; k < n; ++k) g0[k] = (g0[k] - g1[k]) / (2 * t);
        CS_CHECK_REL(mode ? "linkage d2E/dqdp JVP (average angle)" : "linkage d2E/dqdp JVP",
                     cs_test_rel_err(jv, g0, (size_t)n, 1e-12), 1e-8);
        double a = 0, b = 0;
        for (int64_t k = 0; k < n; ++k) a += w[k] * jv[k];
        for (int64_t k = 0; k < np; ++k) b += vj[k] * dp[k];
        CS_CHECK_REL("linkage VJP adjoint of JVP", fabs(a - b) / fabs(b), 1e-11);
        /* d2E/dp2 dp against central differences of dE/dp. */
        double *hv = cs_malloc(sizeof(double) * (size_t)np), *gm = cs_malloc(sizeof(double) * (size_t)np);
        assert_int_equal(cs_linkage_param_hvp(lk, q, dp, hv, &err), CS_OK);
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < np; ++k) pt[k] = p[k] + (side ? -t : t) * dp[k];
            assert_int_equal(cs_linkage_params_set(lk, pt, NULL), CS_OK);
            assert_int_equal(cs_linkage_param_gradient(lk, q, side ? gm : fd, &err), CS_OK);
        }
        assert_int_equal(cs_linkage_params_set(lk, p, NULL), CS_OK);
        for (int64_t k = 0; k < np; ++k) fd[k] = (fd[k] - gm[k]) / (2 * t);
        CS_CHECK_REL("linkage d2E/dp2 . dp", cs_test_rel_err(hv, fd, (size_t)np, 1e-12), 1e-8);
        cs_free(hv), cs_free(gm);
        cs_free(p), cs_free(pt), cs_free(gp), cs_free(fd), cs_free(dp), cs_free(vj), cs_free(w), cs_free(jv);
        cs_free(g0), cs_free(g1);
        cs_linkage_destroy(&lk);
    }
}

int test_params_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rod_param_gradient_matches_finite_differences),
        cmocka_unit_test(rod_param_hessian_matches_finite_differences),
        cmocka_unit_test(linkage_params_round_trip),
        cmocka_unit_test(linkage_param_derivatives_match_finite_differences),
    };
    return cmocka_run_group_tests_name("params", tests, NULL, NULL);
}
