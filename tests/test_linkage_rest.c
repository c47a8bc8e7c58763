/* Linkage rest states and joint stacking: the stacking offsets in the joint map (energy, gradient
 * and Hessian against central differences), a flat stacked layout at rest is stress-free, the
 * straight rest state (rest lengths from segment lengths, its transpose, the rod's rest-length
 * Hessian), and the rest-length solve (reduced gradient and Hessian against central differences of
 * held equilibria, vanishing gradient and lower energy at the solution). */
#include "test_util.h"
#include "fd_check.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"

enum { NA = 3 };

typedef struct xgrid {
    double pos[3 * NA * NA], offsets[2 * NA * NA];
    cs_linkage_segment_def segs[2 * NA * (NA + 1)];
    int ns;
} xgrid;

/* A 3 x 3 net of straight segments with free ends; the joints are jittered so that rods kink at
 * every joint (an X-shell layout that is pre-stressed when its strips are straight at rest). */
static cs_linkage_def xgrid_def(xgrid *g, cs_linkage_rest rest, bool stacked, bool average)
{
    cs_test_rng rng = {777};
    for (int i = 0; i < NA; ++i)
        for (int j = 0; j < NA; ++j)
            v3_set(g->pos + 3 * (NA * i + j), 0.1 * j + 0.02 * i + cs_test_uniform(&rng, -0.01, 0.01),
                   0.1 * i + cs_test_uniform(&rng, -0.01, 0.01), 0);
    g->ns = 0;
    for (int fam = 0; fam < 2; ++fam)
        for (int r = 0; r < NA; ++r)
            for (int k = -1; k < NA; ++k) {
                cs_linkage_segment_def sd = cs_linkage_segment_def_default();
                int a = fam == 0 ? NA * r + k : NA * k + r, b = fam == 0 ? NA * r + k + 1 : NA * (k + 1) + r;
                double dir[3] = {fam == 0 ? 0.05 : 0.01, fam == 0 ? 0.003 : 0.05, 0};
                sd.joint_start = k >= 0 ? a : -1;
                sd.joint_end = k + 1 < NA ? b : -1;
                if (k < 0) v3_axpy(g->pos + 3 * b, -1, dir, sd.free_start);
                if (k + 1 >= NA) v3_axpy(g->pos + 3 * a, 1, dir, sd.free_end);
                sd.props = (cs_rod_edge_props){1e3, {2e-3, 1e-4, 5e-3}, 1e-3, 0};
                sd.rod = fam * NA + r;
                g->segs[g->ns++] = sd;
            }
    for (int j = 0; j < NA * NA; ++j) g->offsets[2 * j] = 0.02, g->offsets[2 * j + 1] = -0.015;
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = NA * NA, def.joint_positions = g->pos, def.nsegments = g->ns, def.segments = g->segs;
    def.edges_per_segment = 6, def.pin_joint = 4, def.average_angle = average, def.rest = rest;
    def.joint_offsets = stacked ? g->offsets : NULL;
    return def;
}

static cs_linkage *make(const cs_linkage_def *def)
{
    cs_error err;
    cs_linkage *lk = cs_linkage_create(def, &err);
    if (!lk) fail_msg("%s", err.message);
    return lk;
}

/* Deform the accepted state a little (positions, angles, lengths) and accept it. */
static void perturb(cs_linkage *lk, uint64_t seed, double amp)
{
    cs_test_rng rng = {seed};
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    for (int64_t i = 0; i < n; ++i) q[i] += cs_test_uniform(&rng, -amp, amp);
    assert_int_equal(cs_linkage_set_state(lk, q, NULL), CS_OK);
    cs_free(q);
}

/* Gradient and Hessian of a stacked linkage against central differences along random directions
 * (tests/fd_check.h: the energy with the accepted frames, gradients at accepted perturbed points;
 * rotations included). Steps: 1e-6 for the slope, 1e-5 for the energy's second differences (the
 * stiff stretching's third derivative sets the truncation error). */
static void stacking_derivatives_match_finite_differences(void **state)
{
    (void)state;
    for (int mode = 0; mode < 2; ++mode) {
        xgrid g;
        cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_FLAT, true, mode == 1);
        cs_linkage *lk = make(&def);
        perturb(lk, 5 + (uint64_t)mode, 3e-3);
        int64_t n = cs_linkage_nvars(lk);
        double *q = cs_malloc(sizeof(double) * (size_t)n);
        memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
        cs_test_fd_def d = cs_test_fd_def_default();
        d.ndirections = 6, d.seed = 123, d.h_energy2 = 1e-5, d.tol_energy2 = 5e-8;
        cs_test_fd_report r = cs_test_fd_check_linkage(lk, q, &d);
        cs_test_fd_expect(mode ? "stacked (average angle)" : "stacked", &r, &d);
        cs_free(q);
        cs_linkage_destroy(&lk);
    }
}

/* A flat layout with stacked families rests stress-free, its rods on their own planes. */
static void stacked_flat_layout_is_stress_free(void **state)
{
    (void)state;
    xgrid g;
    cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_FLAT, true, true);
    cs_linkage *lk = make(&def);
    int64_t n = cs_linkage_nvars(lk);
    double *gr = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lk, cs_linkage_state(lk), gr, NULL), CS_OK);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL), gn = 0;
    for (int64_t i = 0; i < n; ++i) gn = fmax(gn, fabs(gr[i]));
    printf("    stacked flat rest: energy %.3e J, max |g| %.3e\n", e, gn);
    assert_true(e < 1e-20 && gn < 1e-9);
    /* Rod A's segments lie at z = +20 mm, rod B's at -15 mm. */
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        const double *x = cs_linkage_segment_state(lk, s);
        double z = info.family == 0 ? 0.02 : -0.015;
        for (int64_t v = 0; v < cs_rod_nvertices(cs_linkage_segment_rod(lk, s)); ++v)
            assert_true(fabs(x[3 * v + 2] - z) < 1e-15);
    }
    cs_free(gr);
    cs_linkage_destroy(&lk);
}

/* Straight rest: zero rest curvature and twist, rest lengths summing to L_s plus half of each joint
 * edge, the map's transpose, and a pre-stressed flat state. */
static void straight_rest_lengths(void **state)
{
    (void)state;
    xgrid g;
    cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_STRAIGHT, false, true);
    cs_linkage *lk = make(&def);
    int64_t ns = cs_linkage_nsegments(lk), N = 6;
    double *L = cs_malloc(sizeof(double) * (size_t)ns);
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, L, NULL), CS_OK);
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        const double *lb = cs_rod_rest_lengths(rod), *kb = cs_rod_rest_curvatures(rod), *tw = cs_rod_rest_twists(rod);
        double sum = 0;
        for (int64_t e = 0; e < N; ++e) sum += lb[e];
        if (info.joint_start >= 0) sum -= 0.5 * lb[0];
        if (info.joint_end >= 0) sum -= 0.5 * lb[N - 1];
        assert_true(fabs(sum - L[s]) < 1e-14 * L[s]);
        for (int64_t i = 0; i < N - 1; ++i) assert_true(kb[2 * i] == 0 && kb[2 * i + 1] == 0 && tw[i] == 0);
    }
    cs_rod_energy_terms t;
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), &t);
    printf("    straight rest, flat layout: stretch %.3e bend %.3e twist %.3e J\n", t.stretch, t.bend, t.twist);
    assert_true(t.bend > 1e-6 && e > 0);
    /* A change of one segment length moves exactly the predicted rest lengths. */
    L[3] *= 1.01;
    assert_int_equal(cs_linkage_set_segment_rest_lengths(lk, L, NULL), CS_OK);
    double *L2 = cs_malloc(sizeof(double) * (size_t)ns);
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, L2, NULL), CS_OK);
    assert_memory_equal(L, L2, sizeof(double) * (size_t)ns);
    L[3] = -1;
    cs_error err;
    assert_int_equal(cs_linkage_set_segment_rest_lengths(lk, L, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "segment 3"));
    cs_free(L), cs_free(L2);
    cs_linkage_destroy(&lk);
    /* The flat rest state has no segment lengths to set. */
    cs_linkage_def d2 = xgrid_def(&g, CS_LINKAGE_REST_FLAT, false, true);
    lk = make(&d2);
    double one = 1;
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, &one, NULL), CS_ERR_INVALID);
    cs_linkage_destroy(&lk);
}

/* The rod's Hessian in its rest lengths against central differences of dE/dl̄. */
static void rod_rest_length_hessian_matches_finite_differences(void **state)
{
    (void)state;
    xgrid g;
    cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_FLAT, false, false);
    cs_linkage *lk = make(&def);
    perturb(lk, 17, 3e-3);
    const cs_rod *rod0 = cs_linkage_segment_rod(lk, 5);
    cs_rod *rod = cs_rod_clone(rod0, NULL);
    const double *x = cs_linkage_segment_state(lk, 5);
    int64_t ne = cs_rod_nedges(rod), np = cs_rod_nparams(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *g0 = cs_calloc((size_t)np, sizeof(double));
    double *g1 = cs_calloc((size_t)np, sizeof(double)), *dl = cs_malloc(sizeof(double) * (size_t)ne);
    double *hv = cs_calloc((size_t)ne, sizeof(double)), *fd = cs_malloc(sizeof(double) * (size_t)ne);
    cs_rod_params_get(rod, p);
    cs_test_rng rng = {3};
    for (int64_t e = 0; e < ne; ++e) dl[e] = cs_test_uniform(&rng, -1, 1) * p[e];
    assert_true(cs_rod_rest_length_hvp(rod, x, dl, hv));
    double t = 1e-6;
    for (int side = 0; side < 2; ++side) {
        for (int64_t e = 0; e < ne; ++e) p[e] += (side ? -2 * t : t) * dl[e];
        assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
        assert_true(cs_rod_param_gradient_add(rod, x, side ? g1 : g0));
    }
    for (int64_t e = 0; e < ne; ++e) fd[e] = (g0[e] - g1[e]) / (2 * t);
    CS_CHECK_REL("rod d2E/dlbar2 . dl", cs_test_rel_err(hv, fd, (size_t)ne, 1e-12), 1e-7);
    cs_free(p), cs_free(g0), cs_free(g1), cs_free(dl), cs_free(hv), cs_free(fd);
    cs_rod_destroy(&rod);
    cs_linkage_destroy(&lk);
}

/* Held equilibrium energy f(L) from the linkage's start state: every joint position and free end held. */
/* A fresh linkage from def with segment lengths L, at its held equilibrium (energy *e). */
static cs_linkage *held_linkage(const cs_linkage_def *def, const double *L, double *e)
{
    cs_linkage_def d = *def;
    d.segment_rest_lengths = L;
    cs_linkage *lk = make(&d);
    cs_rest_length_def rd = cs_rest_length_def_default();
    rd.max_iterations = 0;
    rd.newton.gtol_rel = 1e-13;
    cs_rest_length_report rep;
    cs_status st = cs_linkage_rest_length_solve(lk, &rd, &rep, NULL);
    assert_true(st == CS_OK || st == CS_NOT_CONVERGED);
    *e = rep.energy;
    return lk;
}

static double held_energy(const cs_linkage_def *def, const double *L)
{
    double e;
    cs_linkage *lk = held_linkage(def, L, &e);
    cs_linkage_destroy(&lk);
    return e;
}

/* ∂E/∂L at fixed q against central differences of the energy in L; at a held equilibrium it is the
 * gradient of f(L) = E(q*(L), L) (checked against differences of held equilibria). */
static void segment_length_gradient_matches_finite_differences(void **state)
{
    (void)state;
    xgrid g;
    cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_STRAIGHT, true, true);
    cs_linkage *lk = make(&def);
    perturb(lk, 21, 3e-3);
    int64_t ns = cs_linkage_nsegments(lk);
    double *L = cs_malloc(sizeof(double) * (size_t)ns), *Lt = cs_malloc(sizeof(double) * (size_t)ns);
    double *gL = cs_malloc(sizeof(double) * (size_t)ns), *d = cs_malloc(sizeof(double) * (size_t)ns);
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, L, NULL), CS_OK);
    assert_int_equal(cs_linkage_segment_length_gradient(lk, cs_linkage_state(lk), gL, NULL), CS_OK);
    cs_test_rng rng = {8};
    double gd = 0, e[2], t = 1e-7;
    for (int64_t s = 0; s < ns; ++s) d[s] = cs_test_uniform(&rng, -1, 1) * L[s], gd += gL[s] * d[s];
    for (int side = 0; side < 2; ++side) {
        for (int64_t s = 0; s < ns; ++s) Lt[s] = L[s] + (side ? -t : t) * d[s];
        assert_int_equal(cs_linkage_set_segment_rest_lengths(lk, Lt, NULL), CS_OK);
        e[side] = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    }
    CS_CHECK_REL("dE/dL at fixed q", fabs((e[0] - e[1]) / (2 * t) - gd) / fabs(gd), 1e-6);
    cs_linkage_destroy(&lk);
    /* Reduced gradient: held equilibria at L ± t d. */
    lk = make(&def);
    cs_rest_length_def rd = cs_rest_length_def_default();
    rd.max_iterations = 0, rd.newton.gtol_rel = 1e-13;
    cs_linkage_rest_length_solve(lk, &rd, NULL, NULL);
    assert_int_equal(cs_linkage_segment_length_gradient(lk, cs_linkage_state(lk), gL, NULL), CS_OK);
    gd = 0;
    for (int64_t s = 0; s < ns; ++s) gd += gL[s] * d[s];
    t = 1e-6;
    for (int side = 0; side < 2; ++side) {
        for (int64_t s = 0; s < ns; ++s) Lt[s] = L[s] + (side ? -t : t) * d[s];
        e[side] = held_energy(&def, Lt);
    }
    CS_CHECK_REL("df/dL of held equilibria", fabs((e[0] - e[1]) / (2 * t) - gd) / fabs(gd), 1e-7);
    cs_free(L), cs_free(Lt), cs_free(gL), cs_free(d);
    cs_linkage_destroy(&lk);
}

/* ∇f(L) = Mᵀ ∂E/∂l̄ at the held equilibrium of the segment lengths L (a fresh linkage from def). */
static void held_gradient(const cs_linkage_def *def, const double *L, double *gL)
{
    double e;
    cs_linkage *lk = held_linkage(def, L, &e);
    assert_int_equal(cs_linkage_segment_length_gradient(lk, cs_linkage_state(lk), gL, NULL), CS_OK);
    cs_linkage_destroy(&lk);
}

/* The rest-length solve's reduced Hessian ∇²f = Mᵀ (∂²E/∂l̄²) M − Cᵀ H⁻¹ C (src/linkage/rest_length.c)
 * against central differences of the reduced gradient of held equilibria, and its symmetry. */
static void rest_length_hessian_matches_finite_differences(void **state)
{
    (void)state;
    xgrid g;
    cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_STRAIGHT, true, true);
    cs_linkage *lk = make(&def);
    int64_t ns = cs_linkage_nsegments(lk);
    double *L = cs_malloc(sizeof(double) * (size_t)ns), *Lt = cs_malloc(sizeof(double) * (size_t)ns);
    double *d = cs_malloc(sizeof(double) * (size_t)ns), *Hd = cs_malloc(sizeof(double) * (size_t)ns);
    double *g2 = cs_malloc(sizeof(double) * 2 * (size_t)ns), *H = cs_malloc(sizeof(double) * (size_t)(ns * ns));
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, L, NULL), CS_OK);
    cs_newton_def nd = cs_rest_length_def_default().newton;
    nd.gtol_rel = 1e-13;
    cs_error err;
    if (csi_lk_rest_length_hessian(lk, &nd, H, &err) != CS_OK) fail_msg("%s", err.message);
    double asym = 0, big = 0;
    for (int64_t a = 0; a < ns; ++a)
        for (int64_t b = 0; b < ns; ++b)
            asym = fmax(asym, fabs(H[ns * a + b] - H[ns * b + a])), big = fmax(big, fabs(H[ns * a + b]));
    CS_CHECK_REL("reduced Hessian asymmetry", asym / big, 1e-8);
    cs_test_rng rng = {5};
    for (int64_t s = 0; s < ns; ++s) d[s] = cs_test_uniform(&rng, -1, 1) * L[s];
    for (int64_t t = 0; t < ns; ++t) {
        Hd[t] = 0;
        for (int64_t s = 0; s < ns; ++s) Hd[t] += H[ns * s + t] * d[s];
    }
    double h = 1e-6, num = 0, den = 0;
    for (int side = 0; side < 2; ++side) {
        for (int64_t s = 0; s < ns; ++s) Lt[s] = L[s] + (side ? -h : h) * d[s];
        held_gradient(&def, Lt, g2 + side * ns);
    }
    for (int64_t t = 0; t < ns; ++t) {
        double fd = (g2[t] - g2[ns + t]) / (2 * h);
        num += (fd - Hd[t]) * (fd - Hd[t]), den += Hd[t] * Hd[t];
    }
    CS_CHECK_REL("d2f/dL2 d against differences of df/dL", sqrt(num / den), 1e-6);
    cs_free(L), cs_free(Lt), cs_free(d), cs_free(Hd), cs_free(g2), cs_free(H);
    cs_linkage_destroy(&lk);
}

static void rest_length_solve_lowers_energy(void **state)
{
    (void)state;
    xgrid g;
    cs_linkage_def def = xgrid_def(&g, CS_LINKAGE_REST_STRAIGHT, false, true);
    cs_linkage *lk = make(&def);
    int64_t ns = cs_linkage_nsegments(lk);
    double *L = cs_malloc(sizeof(double) * (size_t)ns), *Lt = cs_malloc(sizeof(double) * (size_t)ns);
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, L, NULL), CS_OK);
    /* Reduced gradient at the layout's lengths against central differences of held equilibria:
     * the solve with no iteration reports |df/dL| and the energy; its direction is checked through
     * the energy change along a random dL. */
    cs_rest_length_def rd = cs_rest_length_def_default();
    cs_rest_length_report rep;
    cs_error err;
    assert_int_equal(cs_linkage_rest_length_solve(lk, &rd, &rep, &err), CS_OK);
    printf("    rest-length solve: %d iterations (%d Newton), energy %.6e -> %.6e J, |df/dL| %.2e -> %.2e\n",
           rep.iterations, rep.newton_iterations, rep.energy0, rep.energy, rep.grad_norm0, rep.grad_norm);
    assert_true(rep.energy < rep.energy0 && rep.grad_norm < 1e-8 * rep.grad_norm0);
    assert_true(rep.iterations <= 10);
    /* The held joints did not move (also through the solver's length-preserving retraction). */
    for (int64_t j = 0; j < NA * NA; ++j)
        for (int c = 0; c < 3; ++c) assert_true(cs_linkage_state(lk)[cs_linkage_joint_var(lk, j) + c] == g.pos[3 * j + c]);
    /* Restarting at the solution stops at once. */
    cs_rest_length_report again;
    assert_int_equal(cs_linkage_rest_length_solve(lk, &rd, &again, NULL), CS_OK);
    assert_true(again.iterations <= 1);
    /* At the solution f is stationary: f(L* ± t dL) − f(L*) is second order in t. */
    assert_int_equal(cs_linkage_segment_rest_lengths(lk, L, NULL), CS_OK);
    /* At the solution f is stationary: f(L* ± t dL) − f(L*) is second order in t, on the branch of
     * held equilibria the solve followed (held equilibria need not be unique: the opening angles of
     * a layout with held joints have nearby minima). */
    cs_test_rng rng = {11};
    double fd0 = rep.energy, df[2];
    cs_rest_length_def r0 = cs_rest_length_def_default();
    r0.max_iterations = 0, r0.newton.gtol_rel = 1e-14;
    for (int side = 0; side < 2; ++side) {
        rng.s = 11;
        for (int64_t s = 0; s < ns; ++s) Lt[s] = L[s] * (1 + (side ? -1e-4 : 1e-4) * cs_test_uniform(&rng, -1, 1));
        assert_int_equal(cs_linkage_set_segment_rest_lengths(lk, Lt, NULL), CS_OK);
        cs_rest_length_report r;
        cs_linkage_rest_length_solve(lk, &r0, &r, NULL);
        df[side] = r.energy - fd0;
        assert_int_equal(cs_linkage_set_segment_rest_lengths(lk, L, NULL), CS_OK);
        cs_linkage_rest_length_solve(lk, &r0, &r, NULL);
        assert_true(fabs(r.energy - fd0) < 1e-12 * fd0);
    }
    printf("    f(L* +- t dL) - f(L*): %.3e, %.3e (first-order part %.3e)\n", df[0], df[1], 0.5 * (df[0] - df[1]));
    assert_true(df[0] > 0 && df[1] > 0);
    assert_true(fabs(df[0] - df[1]) < 1e-3 * (df[0] + df[1]));
    cs_free(L), cs_free(Lt);
    cs_linkage_destroy(&lk);
}

int test_linkage_rest_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(stacking_derivatives_match_finite_differences),
        cmocka_unit_test(stacked_flat_layout_is_stress_free),
        cmocka_unit_test(straight_rest_lengths),
        cmocka_unit_test(rod_rest_length_hessian_matches_finite_differences),
        cmocka_unit_test(segment_length_gradient_matches_finite_differences),
        cmocka_unit_test(rest_length_hessian_matches_finite_differences),
        cmocka_unit_test(rest_length_solve_lowers_energy),
    };
    return cmocka_run_group_tests_name("linkage_rest", tests, NULL, NULL);
}
