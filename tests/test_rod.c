/* Discrete elastic rod: finite-difference tests of gradient, Hessian and mixed
 * derivative of each energy term on random curved, twisted rods; zero energy in the
 * rest state; invariance under rigid motions; reference-twist continuity. */
#include "test_util.h"
#include "fd_check.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/rod.h"
#include "geom/vec3.h"
#include "rod/rod_internal.h"

enum { NV = 7 };

/* A random curved, non-planar rest polyline (noisy helix; closed: a noisy saddle-shaped ring) with
 * anisotropic, coupled bending stiffness per edge and random rest twist (closed and !twisted: the
 * default rest twist, which spreads the holonomy). */
static cs_rod *random_ring_or_rod(cs_test_rng *rng, int64_t nv, bool closed, bool twisted)
{
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)nv), *twist = cs_malloc(sizeof(double) * (size_t)nv);
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)nv);
    for (int64_t k = 0; k < nv; ++k) {
        double s = closed ? 2 * CS_PI * (double)k / (double)nv : 0.6 * (double)k;
        v3_set(pts + 3 * k, cos(s) + cs_test_uniform(rng, -0.1, 0.1), sin(s) + cs_test_uniform(rng, -0.1, 0.1),
               (closed ? 0.4 * sin(2 * s) : 0.3 * s) + cs_test_uniform(rng, -0.1, 0.1));
        twist[k] = cs_test_uniform(rng, -0.3, 0.3);
        props[k].EA = cs_test_uniform(rng, 1, 3);
        props[k].B[0] = cs_test_uniform(rng, 0.5, 2);
        props[k].B[2] = cs_test_uniform(rng, 0.5, 2);
        props[k].B[1] = cs_test_uniform(rng, -0.3, 0.3);
        props[k].GJ = cs_test_uniform(rng, 0.5, 2);
        props[k].rhoA = 1;
    }
    cs_rod_def def = cs_rod_def_default();
    def.nv = nv, def.rest_points = pts, def.props = props, def.rest_twist = twisted ? twist : NULL;
    def.closed = closed;
    cs_error err;
    cs_rod *rod = cs_rod_create(&def, &err);
    if (!rod) fail_msg("cs_rod_create: %s", err.message);
    cs_free(pts), cs_free(twist), cs_free(props);
    return rod;
}

static cs_rod *random_rod(cs_test_rng *rng, int64_t nv) { return random_ring_or_rod(rng, nv, false, true); }

/* A deformed state near the rest state, frames transported from rest, plus random section
 * scales and rest-length changes so that every parameter has an effect. */
static double *random_state(cs_test_rng *rng, cs_rod *rod)
{
    int64_t n = cs_rod_nvars(rod);
    double *x = cs_malloc(sizeof(double) * (size_t)n);
    cs_rod_rest_state(rod, x);
    for (int64_t k = 0; k < n; ++k) x[k] += cs_test_uniform(rng, -0.15, 0.15);
    cs_error err;
    assert_int_equal(cs_rod_set_state(rod, x, &err), CS_OK);
    int64_t np = cs_rod_nparams(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_params_get(rod, p);
    for (int64_t k = 0; k < np; ++k) p[k] *= cs_test_uniform(rng, 0.9, 1.1);
    assert_int_equal(cs_rod_params_set(rod, p, &err), CS_OK);
    cs_free(p);
    return x;
}

static const struct {
    unsigned mask;
    const char *name;
} TERMS[] = {{CS_ROD_STRETCH, "stretch"}, {CS_ROD_BEND, "bend"}, {CS_ROD_TWIST, "twist"}, {CS_ROD_ALL, "total"}};

/* Every term alone and all together on three random rods (closed: rings): columns, then random
 * directions. */
static void check_random_rods(uint64_t seed, bool closed)
{
    cs_test_rng rng = {seed};
    cs_test_fd_def d = cs_test_fd_def_default();
    for (int trial = 0; trial < 3; ++trial) {
        cs_rod *rod = random_ring_or_rod(&rng, NV, closed, trial != 1);
        double *x = random_state(&rng, rod);
        for (size_t t = 0; t < sizeof TERMS / sizeof TERMS[0]; ++t) {
            cs_rod_set_terms(rod, TERMS[t].mask);
            char label[96];
            snprintf(label, sizeof label, "%s%s (trial %d)", closed ? "closed, " : "", TERMS[t].name, trial);
            for (int dirs = 0; dirs <= 6; dirs += 6) { /* columns, then random directions */
                d.ndirections = dirs, d.seed = 7 + (uint64_t)trial;
                cs_test_fd_report r = cs_test_fd_check_rod(rod, x, &d);
                cs_test_fd_expect(label, &r, &d);
            }
        }
        cs_free(x);
        cs_rod_destroy(&rod);
    }
}

static void derivatives_match_finite_differences(void **state)
{
    (void)state;
    check_random_rods(0x9E3779B97F4A7C15ULL, false);
}

/* Closed rods (rings, include/cshell/rod.h): the closing edge and the stencil at vertex 0 too. */
static void closed_rod_derivatives_match_finite_differences(void **state)
{
    (void)state;
    check_random_rods(0xC105EDULL, true);
}

/* Point couples (cs_rod_problem_add_couple; their potential in src/rod/rod_problem.c): the problem's
 * gradient and Hessian with random couples at an end, inside and (rings) at vertex 0, on an open rod
 * and a ring, against central differences; the couples really load the rod (their gradient is a
 * sizeable part of the total). */
static void couples_match_finite_differences(void **state)
{
    (void)state;
    cs_test_rng rng = {0xC0FFEEULL};
    cs_test_fd_def d = cs_test_fd_def_default();
    for (int closed = 0; closed < 2; ++closed) {
        cs_rod *rod = random_ring_or_rod(&rng, NV, closed, true);
        double *x = random_state(&rng, rod);
        cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
        const int64_t at[3] = {0, 3, NV - 1};
        for (int k = 0; k < 3; ++k) {
            double m[3] = {cs_test_uniform(&rng, -1, 1), cs_test_uniform(&rng, -1, 1), cs_test_uniform(&rng, -1, 1)};
            assert_int_equal(cs_rod_problem_add_couple(p, at[k], m, NULL), CS_OK);
        }
        int64_t n = cs_rod_nvars(rod);
        double *g = cs_calloc((size_t)n, sizeof(double)), *ge = cs_calloc((size_t)n, sizeof(double));
        cs_model model = cs_rod_problem_model(p);
        assert_int_equal(model.accept(model.ctx, x, NULL), CS_OK);
        model.gradient(model.ctx, x, g, NULL);
        cs_rod_gradient_add(rod, x, ge);
        double share = 0;
        for (int64_t k = 0; k < n; ++k) share = fmax(share, fabs(g[k] - ge[k]));
        printf("    %s: max |couple gradient| %.3f\n", closed ? "ring" : "open rod", share);
        assert_true(share > 0.1);
        for (int dirs = 0; dirs <= 6; dirs += 6) {
            d.ndirections = dirs, d.seed = 99;
            cs_test_fd_report r = cs_test_fd_check_rod_problem(p, x, &d);
            cs_test_fd_expect(closed ? "couples on a ring" : "couples on an open rod", &r, &d);
        }
        double m[3] = {0, 0, NAN};
        assert_int_equal(cs_rod_problem_add_couple(p, 1, m, NULL), CS_ERR_INVALID);
        assert_int_equal(cs_rod_problem_add_couple(p, NV, m, NULL), CS_ERR_INVALID);
        cs_free(g), cs_free(ge), cs_free(x);
        cs_rod_problem_destroy(&p);
        cs_rod_destroy(&rod);
    }
}

/* Mixed derivative: JVP against central differences of the gradient in p, VJP against JVP. */
static void check_mixed_derivative(uint64_t seed, bool closed)
{
    cs_test_rng rng = {seed};
    cs_rod *rod = random_ring_or_rod(&rng, NV, closed, true);
    double *x = random_state(&rng, rod);
    int64_t n = cs_rod_nvars(rod), np = cs_rod_nparams(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *dp = cs_malloc(sizeof(double) * (size_t)np);
    double *q = cs_malloc(sizeof(double) * (size_t)np), *w = cs_malloc(sizeof(double) * (size_t)n);
    double *jv = cs_calloc((size_t)n, sizeof(double)), *fd = cs_calloc((size_t)n, sizeof(double));
    double *gp = cs_calloc((size_t)n, sizeof(double)), *vj = cs_calloc((size_t)np, sizeof(double));
    cs_rod_params_get(rod, p);
    for (size_t t = 0; t < sizeof TERMS / sizeof TERMS[0]; ++t) {
        cs_rod_set_terms(rod, TERMS[t].mask);
        for (int64_t k = 0; k < np; ++k) dp[k] = cs_test_uniform(&rng, -1, 1);
        for (int64_t k = 0; k < n; ++k) w[k] = cs_test_uniform(&rng, -1, 1);
        memset(jv, 0, sizeof(double) * (size_t)n);
        memset(vj, 0, sizeof(double) * (size_t)np);
        cs_rod_mixed_jvp(rod, x, dp, jv);
        cs_rod_mixed_vjp(rod, x, w, vj);
        const double h = 1e-6;
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < np; ++k) q[k] = p[k] + (side ? -h : h) * dp[k];
            assert_int_equal(cs_rod_params_set(rod, q, NULL), CS_OK);
            memset(gp, 0, sizeof(double) * (size_t)n);
            cs_rod_gradient_add(rod, x, gp);
            for (int64_t k = 0; k < n; ++k) fd[k] = side ? (fd[k] - gp[k]) / (2 * h) : gp[k];
        }
        assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
        char label[96];
        snprintf(label, sizeof label, "mixed d2E/dxdp JVP %s%s", closed ? "closed, " : "", TERMS[t].name);
        CS_CHECK_REL(label, cs_test_rel_err(jv, fd, (size_t)n, 1e-8), 1e-8);
        double a = 0, b = 0;
        for (int64_t k = 0; k < n; ++k) a += w[k] * jv[k];
        for (int64_t k = 0; k < np; ++k) b += vj[k] * dp[k];
        snprintf(label, sizeof label, "mixed VJP adjoint of JVP %s", TERMS[t].name);
        CS_CHECK_REL(label, fabs(a - b) / fmax(fabs(b), 1e-12), 1e-12);
    }
    cs_free(p), cs_free(dp), cs_free(q), cs_free(w), cs_free(jv), cs_free(fd), cs_free(gp), cs_free(vj), cs_free(x);
    cs_rod_destroy(&rod);
}

static void mixed_derivative_matches_finite_differences(void **state)
{
    (void)state;
    check_mixed_derivative(12345, false);
    check_mixed_derivative(54321, true);
}

/* A curved, twisted rest polyline is a zero-energy, zero-gradient state. */
static void rest_state_has_zero_energy_and_gradient(void **state)
{
    (void)state;
    cs_test_rng rng = {777};
    cs_rod *rod = random_rod(&rng, 12);
    int64_t n = cs_rod_nvars(rod);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *g = cs_calloc((size_t)n, sizeof(double));
    cs_rod_rest_state(rod, x);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    cs_rod_energy_terms t;
    double e = cs_rod_energy(rod, x, &t);
    cs_rod_gradient_add(rod, x, g);
    double gn = 0;
    for (int64_t k = 0; k < n; ++k) gn = fmax(gn, fabs(g[k]));
    printf("    rest energy %.3e (stretch %.1e bend %.1e twist %.1e), max |grad| %.3e\n", e, t.stretch, t.bend,
           t.twist, gn);
    assert_true(e < 1e-24);
    assert_true(gn < 1e-12);
    /* The rest curvature is really non-zero: the test is not about a straight rod. */
    double *p = cs_malloc(sizeof(double) * (size_t)cs_rod_nparams(rod));
    cs_rod_params_get(rod, p);
    assert_true(fabs(p[cs_rod_nedges(rod)]) + fabs(p[cs_rod_nedges(rod) + 1]) > 0.1);
    cs_free(p), cs_free(x), cs_free(g);
    cs_rod_destroy(&rod);
}

/* A closed rod built without rest twists closes its material frame up by spreading the holonomy of
 * parallel transport around its rest polygon evenly (cs_rod_def): its rest state is stress free,
 * the seam's stencil included, and the spread twist is really there (the saddle-shaped ring's
 * tangent indicatrix encloses a solid angle that is no multiple of 2π). */
static void closed_rest_state_is_stress_free(void **state)
{
    (void)state;
    cs_test_rng rng = {31337};
    cs_rod *rod = random_ring_or_rod(&rng, 12, true, false);
    int64_t n = cs_rod_nvars(rod), ni = cs_rod_nstencils(rod);
    assert_true(cs_rod_closed(rod));
    assert_int_equal(cs_rod_nedges(rod), 12);
    assert_int_equal(ni, 12);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *g = cs_calloc((size_t)n, sizeof(double));
    cs_rod_rest_state(rod, x);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    cs_rod_energy_terms t;
    double e = cs_rod_energy(rod, x, &t), gn = 0, seam[2], m0;
    cs_rod_gradient_add(rod, x, g);
    for (int64_t k = 0; k < n; ++k) gn = fmax(gn, fabs(g[k]));
    const double *mbar = cs_rod_rest_twists(rod);
    cs_rod_vertex_strain(rod, x, 0, seam, &m0);
    printf("    closed rest energy %.3e (bend %.1e twist %.1e), max |grad| %.3e; rest twist %.6f rad per vertex, "
           "seam twist %.6f rad\n", e, t.bend, t.twist, gn, mbar[0], m0);
    assert_true(e < 1e-24);
    assert_true(gn < 1e-12);
    for (int64_t i = 1; i < ni; ++i) assert_true(fabs(mbar[i] - mbar[0]) < 1e-15);
    assert_true(fabs(mbar[0]) > 1e-3);
    CS_CHECK_REL("seam twist vs spread rest twist", fabs(m0 - mbar[ni - 1]) / fabs(mbar[0]), 1e-13);
    cs_free(x), cs_free(g);
    cs_rod_destroy(&rod);
}

/* The total twist of a ring, Σ m_i = Σ m_ref,i + Σ (θ^i − θ^{i−1}), does not depend on the material
 * angles (the differences telescope around the loop, the closing stencil's θ^0 − θ^{nv−1} included):
 * only the reference frames (the geometry and its history) carry it. */
static void closed_total_twist_ignores_material_angles(void **state)
{
    (void)state;
    cs_test_rng rng = {4711};
    cs_rod *rod = random_ring_or_rod(&rng, 9, true, true);
    double *x = random_state(&rng, rod);
    int64_t nv = cs_rod_nvertices(rod);
    double k[2], m, sum0 = 0, sum1 = 0, moved = 0;
    for (int64_t v = 0; v < nv; ++v) cs_rod_vertex_strain(rod, x, v, k, &m), sum0 += m;
    for (int64_t j = 0; j < cs_rod_nedges(rod); ++j) x[cs_rod_theta_index(rod, j)] += cs_test_uniform(&rng, -1, 1);
    for (int64_t v = 0; v < nv; ++v) {
        double before = m;
        cs_rod_vertex_strain(rod, x, v, k, &m), sum1 += m;
        moved += fabs(m - before);
    }
    printf("    total twist %.15f rad, after random material angles %.15f rad\n", sum0, sum1);
    assert_true(moved > 0.5);
    CS_CHECK_REL("total twist of a ring vs material angles", fabs(sum1 - sum0) / fabs(sum0), 1e-13);
    cs_free(x);
    cs_rod_destroy(&rod);
}

/* Rigid motion: rotating positions together with the stored frames, or translating,
 * leaves the energy unchanged. */
static void energy_is_invariant_under_rigid_motion(void **state)
{
    (void)state;
    cs_test_rng rng = {4242};
    cs_rod *rod = random_rod(&rng, NV);
    double *x = random_state(&rng, rod);
    double e0 = cs_rod_energy(rod, x, NULL);
    cs_rod *c = cs_rod_clone(rod, NULL);
    int64_t n = cs_rod_nvars(rod);
    double *y = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(y, x, sizeof(double) * (size_t)n);
    double axis[3] = {0.3, -0.5, 0.8}, shift[3] = {1.5, -2.0, 0.7};
    v3_normalize(axis);
    const double angle = 1.1;
    for (int64_t v = 0; v < c->nv; ++v) {
        v3_rotate(axis, angle, y + 3 * v, y + 3 * v);
        v3_add(y + 3 * v, shift, y + 3 * v);
    }
    for (int64_t j = 0; j < c->ne; ++j) {
        v3_rotate(axis, angle, c->src_t + 3 * j, c->src_t + 3 * j);
        v3_rotate(axis, angle, c->src_a + 3 * j, c->src_a + 3 * j);
    }
    double e1 = cs_rod_energy(c, y, NULL);
    CS_CHECK_REL("energy after rotation + translation", fabs(e1 - e0) / e0, 1e-12);
    cs_free(x), cs_free(y);
    cs_rod_destroy(&c);
    cs_rod_destroy(&rod);
}

/* Reference twist is tracked continuously through frame updates, beyond ±π: swinging the
 * second edge of a 3-vertex rod around the cone of half-angle α about the first edge makes
 * time-parallel frames pick up the geometric phase 2π(1 - cos α) per turn (holonomy of
 * parallel transport = enclosed solid angle; Bergou et al. 2010 §4). Three turns with
 * α = 100° accumulate 22.1 rad. */
static void reference_twist_tracks_geometric_phase(void **state)
{
    (void)state;
    const double alpha = 100.0 * CS_PI / 180.0;
    double pts[9] = {-1, 0, 0, 0, 0, 0, cos(alpha), sin(alpha), 0};
    cs_rod_edge_props props[2] = {{1, {1, 0, 1}, 1, 1}, {1, {1, 0, 1}, 1, 1}};
    cs_rod_def def = cs_rod_def_default();
    def.nv = 3, def.rest_points = pts, def.props = props;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    double x[11];
    cs_rod_rest_state(rod, x);
    double k[2], m0, m1;
    cs_rod_vertex_strain(rod, x, 1, k, &m0);
    const int turns = 3, steps = 3000;
    for (int s = 1; s <= turns * steps; ++s) {
        double phi = 2 * CS_PI * s / steps;
        v3_set(x + 6, cos(alpha), sin(alpha) * cos(phi), sin(alpha) * sin(phi));
        assert_int_equal(cs_rod_update_frames(rod, x, NULL), CS_OK);
    }
    cs_rod_vertex_strain(rod, x, 1, k, &m1);
    double expected = turns * 2 * CS_PI * (1 - cos(alpha));
    printf("    accumulated reference twist %.9f rad, geometric phase %.9f rad\n", fabs(m1 - m0), expected);
    CS_CHECK_REL("geometric phase after 3 turns", fabs(fabs(m1 - m0) - expected) / expected, 3e-7);
    cs_rod_destroy(&rod);
}

/* Invalid definitions are rejected with a message. */
static void invalid_rods_are_rejected(void **state)
{
    (void)state;
    double pts[9] = {0, 0, 0, 1, 0, 0, 1, 0, 0};
    cs_rod_edge_props props[2] = {{1, {1, 0, 1}, 1, 1}, {1, {1, 0, 1}, 1, 1}};
    cs_rod_def def = cs_rod_def_default();
    def.nv = 3, def.rest_points = pts, def.props = props;
    cs_error err;
    assert_null(cs_rod_create(&def, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "zero rest length"));
    pts[6] = 0.5; /* out along x and back: a cusp at vertex 1 */
    assert_null(cs_rod_create(&def, &err));
    assert_non_null(strstr(err.message, "rest polyline folds back at vertex 1"));
    pts[6] = 2;
    props[1].GJ = -1;
    assert_null(cs_rod_create(&def, &err));
    assert_non_null(strstr(err.message, "stiffness"));
    props[1].GJ = 1;
    pts[4] = NAN;
    assert_null(cs_rod_create(&def, &err));
    assert_non_null(strstr(err.message, "NaN"));
    pts[4] = 0;
    def.nv = 1;
    assert_null(cs_rod_create(&def, &err));
}

int test_rod_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(derivatives_match_finite_differences),
        cmocka_unit_test(closed_rod_derivatives_match_finite_differences),
        cmocka_unit_test(couples_match_finite_differences),
        cmocka_unit_test(mixed_derivative_matches_finite_differences),
        cmocka_unit_test(rest_state_has_zero_energy_and_gradient),
        cmocka_unit_test(closed_rest_state_is_stress_free),
        cmocka_unit_test(closed_total_twist_ignores_material_angles),
        cmocka_unit_test(energy_is_invariant_under_rigid_motion),
        cmocka_unit_test(reference_twist_tracks_geometric_phase),
        cmocka_unit_test(invalid_rods_are_rejected),
    };
    return cmocka_run_group_tests_name("rod", tests, NULL, NULL);
}
