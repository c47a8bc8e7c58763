/* Validation of the rod model and the Newton solver against closed-form results of
 * elasticity: Euler buckling loads, the large-deflection cantilever (Bisshopp &
 * Drucker 1945), and the torque of a rod twisted between clamps. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/newton.h"
#include "cshell/rod.h"
#include "geom/vec3.h"

/* A straight rod of n edges along +x, length L, isotropic bending stiffness EI. */
static cs_rod *straight_rod(int64_t ne, double L, double EA, double EI, double GJ, double rhoA)
{
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)(ne + 1));
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)ne);
    for (int64_t k = 0; k <= ne; ++k) v3_set(pts + 3 * k, L * (double)k / (double)ne, 0, 0);
    for (int64_t k = 0; k < ne; ++k) props[k] = (cs_rod_edge_props){EA, {EI, 0, EI}, GJ, rhoA};
    cs_rod_def def = cs_rod_def_default();
    double d2[3] = {0, 0, 1};
    def.nv = ne + 1, def.rest_points = pts, def.props = props, def.rest_d2 = d2;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    cs_free(pts), cs_free(props);
    return rod;
}

/* Newton solve; escape = false keeps the solver on a symmetric branch (no negative-curvature
 * steps) so that the stability of that branch can be examined. */
static cs_newton_report solve_branch(cs_rod_problem *p, double *x, bool escape)
{
    cs_model m = cs_rod_problem_model(p);
    cs_newton_def def = cs_newton_def_default();
    def.negative_curvature = escape;
    def.max_iter = 200;
    def.verbose = getenv("CS_VERBOSE") != NULL;
    cs_error err;
    cs_newton *s = cs_newton_create(&m, cs_rod_problem_fixed(p), &def, &err);
    if (!s) fail_msg("cs_newton_create: %s", err.message);
    cs_newton_report rep;
    cs_status st = cs_newton_solve(s, x, &rep, &err);
    if (st < 0) fail_msg("cs_newton_solve: %s", err.message);
    cs_newton_destroy(&s);
    return rep;
}

static cs_newton_report solve(cs_rod_problem *p, double *x) { return solve_branch(p, x, true); }

/* Planar problem: every vertex held in z, which also removes the rigid rotation of a
 * buckled pinned column about the line through its supports. */
static void hold_in_plane(cs_rod_problem *p, int64_t nv)
{
    const bool z[3] = {false, false, true};
    for (int64_t v = 0; v < nv; ++v) cs_rod_problem_pin(p, v, z, NULL);
}

/* Is the straight equilibrium under axial compression P stable? Supports: vertex 0 pinned,
 * the last vertex on the axis (free to slide along x), θ^0 fixed; for the clamped-free
 * column the first edge is clamped and the tip is free. Buckling in the xy-plane. */
static cs_rod_problem *column_problem(cs_rod *rod, int64_t ne, double P, bool clamped_free)
{
    cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
    if (clamped_free) {
        cs_rod_problem_clamp(p, 0, NULL);
    } else {
        cs_rod_problem_pin(p, 0, NULL, NULL);
        const bool yz[3] = {false, true, true};
        cs_rod_problem_pin(p, ne, yz, NULL);
        cs_rod_problem_fix_theta(p, 0, NULL);
    }
    hold_in_plane(p, ne + 1);
    double f[3] = {-P, 0, 0};
    cs_rod_problem_add_force(p, ne, f, NULL);
    return p;
}

static bool straight_column_stable(int64_t ne, double L, double EI, double P, bool clamped_free)
{
    cs_rod *rod = straight_rod(ne, L, 1e6 * EI / (L * L), EI, EI, 0);
    cs_rod_problem *p = column_problem(rod, ne, P, clamped_free);
    double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(rod));
    cs_rod_rest_state(rod, x);
    cs_newton_report rep = solve_branch(p, x, false);
    assert_int_equal(rep.status, CS_OK);
    cs_free(x);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
    return rep.stable;
}

/* Critical load by bisection on the stability of the straight state. */
static double critical_load(int64_t ne, double L, double EI, double guess, bool clamped_free)
{
    double lo = 0.5 * guess, hi = 1.5 * guess;
    assert_true(straight_column_stable(ne, L, EI, lo, clamped_free));
    assert_false(straight_column_stable(ne, L, EI, hi, clamped_free));
    for (int it = 0; it < 30; ++it) {
        double mid = 0.5 * (lo + hi);
        if (straight_column_stable(ne, L, EI, mid, clamped_free)) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* Euler (1744): pinned-pinned column P_cr = π² EI / L², clamped-free P_cr = π² EI / (4 L²)
 * (Timoshenko & Gere, Theory of Elastic Stability, 1961, §2.1-2.3). Discretization: 40
 * edges; the second-difference error of the lowest mode is ≈ (π h / L)²/12 ≈ 5e-4. */
static void euler_buckling_loads(void **state)
{
    (void)state;
    const double L = 1.0, EI = 2.0;
    double pp = CS_PI * CS_PI * EI / (L * L);
    /* The clamp holds the first edge: the free column starts at its midpoint. */
    double Lb = L - 0.5 * L / 40, cf = CS_PI * CS_PI * EI / (4 * Lb * Lb);
    double Ppp = critical_load(40, L, EI, pp, false);
    double Pcf = critical_load(40, L, EI, cf, true);
    CS_CHECK_REL("Euler load, pinned-pinned, 40 edges", fabs(Ppp - pp) / pp, 2e-3);
    CS_CHECK_REL("Euler load, clamped-free, 40 edges", fabs(Pcf - cf) / cf, 2e-3);
}

/* Complete elliptic integral of the first kind K(k) by the arithmetic-geometric mean. */
static double elliptic_k(double k)
{
    double a = 1, b = sqrt(1 - k * k);
    for (int i = 0; i < 40; ++i) {
        double an = 0.5 * (a + b);
        b = sqrt(a * b), a = an;
    }
    return CS_PI / (2 * a);
}

/* Past the Euler load, a slightly perturbed column buckles: the solver must find a bent,
 * stable equilibrium whose energy is below the straight (unstable) state's. */
static void column_buckles_past_euler_load(void **state)
{
    (void)state;
    const int64_t ne = 40;
    const double L = 1, EI = 2, P = 1.3 * CS_PI * CS_PI * EI / (L * L);
    cs_rod *rod = straight_rod(ne, L, 1e6, EI, EI, 0);
    cs_rod_problem *p = column_problem(rod, ne, P, false);
    double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(rod));
    cs_rod_rest_state(rod, x);
    for (int64_t k = 1; k < ne; ++k) x[3 * k + 1] = 1e-3 * sin(CS_PI * (double)k / (double)ne);
    cs_rod_set_state(rod, x, NULL);
    cs_newton_report rep = solve(p, x);
    double mid = fabs(x[3 * (ne / 2) + 1]);
    printf("    P = 1.3 P_cr: status %s, %d iterations, stable %d, midspan deflection %.4f L\n",
           cs_status_name(rep.status), rep.iterations, rep.stable, mid / L);
    assert_int_equal(rep.status, CS_OK);
    assert_true(rep.stable);
    /* Elastica of the pinned column (Timoshenko & Gere §2.7): with k = sin(α/2) from
     * 2K(k)/π = sqrt(P/P_cr), the midspan deflection is δ = 2k/ω = k L / K(k). */
    double lo = 0, hi = 0.999, target = 0.5 * CS_PI * sqrt(P / (CS_PI * CS_PI * EI / (L * L)));
    for (int it = 0; it < 60; ++it) {
        double k = 0.5 * (lo + hi);
        if (elliptic_k(k) < target) lo = k;
        else hi = k;
    }
    double expected = lo / elliptic_k(lo) * L;
    printf("    elastica midspan deflection %.5f L\n", expected / L);
    CS_CHECK_REL("buckled column midspan deflection, 40 edges", fabs(mid - expected) / expected, 5e-3);
    cs_free(x);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
}

/* Cantilever under a vertical dead tip load, PL²/EI = α: tip deflection v and horizontal
 * shortening u from Bisshopp & Drucker, "Large deflection of cantilever beams", Quart.
 * Appl. Math. 3 (1945) 272-275 (values as tabulated by Mattiasson 1981, Int. J. Numer.
 * Meth. Eng. 17, Table I). Discretization: 60 edges, inextensible limit EA = 1e7 EI/L². */
static void cantilever_large_deflection(void **state)
{
    (void)state;
    static const struct {
        double alpha, v, u;
    } table[] = {{1, 0.30172, 0.05643}, {2, 0.49346, 0.16064}, {5, 0.71379, 0.38763}, {10, 0.81061, 0.55500}};
    const int64_t ne = 60;
    const double L = 1, EI = 1;
    for (size_t k = 0; k < sizeof table / sizeof table[0]; ++k) {
        cs_rod *rod = straight_rod(ne, L, 1e7, EI, EI, 0);
        cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
        cs_rod_problem_clamp(p, 0, NULL);
        /* The clamp fixes the first edge, so the beam of length Lb starts at its midpoint. */
        double x0 = 0.5 * L / (double)ne, Lb = L - x0;
        double f[3] = {0, -table[k].alpha * EI / (Lb * Lb), 0};
        cs_rod_problem_add_force(p, ne, f, NULL);
        double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(rod));
        cs_rod_rest_state(rod, x);
        cs_newton_report rep = solve(p, x);
        assert_int_equal(rep.status, CS_OK);
        double v = -x[3 * ne + 1] / Lb, u = 1 - (x[3 * ne] - x0) / Lb;
        char label[96];
        printf("    alpha %-4g: v/L %.5f (table %.5f), u/L %.5f (table %.5f), %d iterations\n", table[k].alpha,
               v, table[k].v, u, table[k].u, rep.iterations);
        snprintf(label, sizeof label, "cantilever tip deflection, alpha = %g", table[k].alpha);
        CS_CHECK_REL(label, fabs(v - table[k].v) / table[k].v, 3e-3);
        snprintf(label, sizeof label, "cantilever tip shortening, alpha = %g", table[k].alpha);
        CS_CHECK_REL(label, fabs(u - table[k].u) / table[k].u, 5e-3);
        cs_free(x);
        cs_rod_problem_destroy(&p);
        cs_rod_destroy(&rod);
    }
}

/* Rod twisted between clamps (Saint-Venant torsion of a straight bar): T = GJ Φ / L with
 * L the free length between the clamped edges' midpoints. The discrete model reproduces
 * it exactly (uniform twist), so the tolerance is round-off; also checks the reaction. */
static void torque_of_rod_twisted_between_clamps(void **state)
{
    (void)state;
    const int64_t ne = 30;
    const double L = 2, GJ = 0.7, angles[] = {0.5, CS_PI, 2 * CS_PI};
    for (size_t k = 0; k < 3; ++k) {
        cs_rod *rod = straight_rod(ne, L, 100, 1, GJ, 0);
        cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
        cs_rod_problem_clamp(p, 0, NULL);
        cs_rod_problem_clamp(p, 1, NULL);
        int64_t n = cs_rod_nvars(rod);
        double *x = cs_malloc(sizeof(double) * (size_t)n), *r = cs_malloc(sizeof(double) * (size_t)n);
        cs_rod_rest_state(rod, x);
        x[cs_rod_theta_index(rod, ne - 1)] = angles[k];
        cs_rod_set_state(rod, x, NULL);
        cs_newton_report rep = solve(p, x);
        assert_int_equal(rep.status, CS_OK);
        cs_rod_problem_reactions(p, x, r);
        double Leff = L * (double)(ne - 1) / (double)ne, T = GJ * angles[k] / Leff;
        double Tend = r[cs_rod_theta_index(rod, ne - 1)], Tstart = r[cs_rod_theta_index(rod, 0)];
        printf("    twist %.4f rad: torque %.12f (closed form %.12f), opposite end %.12f\n", angles[k], Tend, T,
               Tstart);
        CS_CHECK_REL("torque of the twisted rod", fabs(Tend - T) / T, 1e-9);
        CS_CHECK_REL("torque balance between the clamps", fabs(Tend + Tstart) / T, 1e-9);
        cs_free(x), cs_free(r);
        cs_rod_problem_destroy(&p);
        cs_rod_destroy(&rod);
    }
}

/* Gravity on a clamped cantilever, small deflection: tip deflection q L⁴/(8 EI) with
 * q = ρ A g (Euler-Bernoulli; Timoshenko & Gere, Mechanics of Materials, Table G-1). */
static void cantilever_under_self_weight(void **state)
{
    (void)state;
    const int64_t ne = 80;
    const double L = 1, EI = 1, rhoA = 1e-3, g = 9.81;
    cs_rod *rod = straight_rod(ne, L, 1e8, EI, EI, rhoA);
    int64_t n = cs_rod_nvars(rod);
    cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
    cs_rod_problem_clamp(p, 0, NULL);
    double gv[3] = {0, 0, -g};
    cs_rod_problem_set_gravity(p, gv, NULL);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *r = cs_malloc(sizeof(double) * (size_t)n);
    cs_rod_rest_state(rod, x);
    cs_newton_report rep = solve(p, x);
    assert_int_equal(rep.status, CS_OK);
    double q = rhoA * g, Lb = L - 0.5 * L / (double)ne;
    double expected = q * Lb * Lb * Lb * Lb / (8 * EI), tip = -x[3 * ne + 2];
    printf("    tip deflection %.6e (beam theory %.6e)\n", tip, expected);
    CS_CHECK_REL("self-weight cantilever tip deflection", fabs(tip - expected) / expected, 2e-2);
    /* The clamp carries the whole weight. */
    cs_rod_problem_reactions(p, x, r);
    double Rz = r[2] + r[5], W = q * L;
    CS_CHECK_REL("vertical reaction equals the weight", fabs(Rz - W) / W, 1e-9);
    cs_free(x), cs_free(r);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
}

int test_rod_validation_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(euler_buckling_loads),
        cmocka_unit_test(column_buckles_past_euler_load),
        cmocka_unit_test(cantilever_large_deflection),
        cmocka_unit_test(torque_of_rod_twisted_between_clamps),
        cmocka_unit_test(cantilever_under_self_weight),
    };
    return cmocka_run_group_tests_name("rod_validation", tests, NULL, NULL);
}
