/* Validation of the rod model and the Newton solver against closed-form results of
 * elasticity: Euler buckling loads, the large-deflection cantilever (Bisshopp &
 * Drucker 1945), the torque of a rod twisted between clamps, Michell's instability of a
 * twisted ring (closed rods) and a strip bent into a circle by an end couple (point couples). */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/eigen.h"
#include "cshell/newton.h"
#include "cshell/rod.h"
#include "geom/vec3.h"
#include "straight_rod.h"

/* A straight rod of n edges along +x, length L, isotropic bending stiffness EI. */
static cs_rod *straight_rod(int64_t ne, double L, double EA, double EI, double GJ, double rhoA)
{
    return cs_test_straight_rod(ne, L, (cs_rod_edge_props){EA, {EI, 0, EI}, GJ, rhoA});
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
    CS_CHECK_REL("Euler load, pinned-pinned, 40 edges", fabs(Ppp - pp) / pp, 1e-3);
    CS_CHECK_REL("Euler load, clamped-free, 40 edges", fabs(Pcf - cf) / cf, 5e-4);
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
        CS_CHECK_REL(label, fabs(v - table[k].v) / table[k].v, 1e-3);
        snprintf(label, sizeof label, "cantilever tip shortening, alpha = %g", table[k].alpha);
        CS_CHECK_REL(label, fabs(u - table[k].u) / table[k].u, 1.5e-3);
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
        CS_CHECK_REL("torque of the twisted rod", fabs(Tend - T) / T, 1e-12);
        CS_CHECK_REL("torque balance between the clamps", fabs(Tend + Tstart) / T, 1e-12);
        cs_free(x), cs_free(r);
        cs_rod_problem_destroy(&p);
        cs_rod_destroy(&rod);
    }
}

/* Gravity on a clamped cantilever, small deflection: tip deflection q L⁴/(8 EI) with
 * q = ρ A g (Euler-Bernoulli; Timoshenko & Gere, Mechanics of Materials, Table G-1). The lumped
 * masses (half of each adjacent edge's) leave an O(h²) error, 8e-5 on 80 edges; a mass lumped on
 * one end of each edge instead moves the load by h/2 and the deflection by 1.7e-2. */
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
    CS_CHECK_REL("self-weight cantilever tip deflection", fabs(tip - expected) / expected, 4e-4);
    /* The clamp carries the whole weight. */
    cs_rod_problem_reactions(p, x, r);
    double Rz = r[2] + r[5], W = q * L;
    CS_CHECK_REL("vertical reaction equals the weight", fabs(Rz - W) / W, 1e-9);
    cs_free(x), cs_free(r);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
}

/* Naturally curved rod under an end couple (Kirchhoff rod theory: Landau & Lifshitz, Theory of
 * Elasticity, §18-19; Love, Treatise on the Mathematical Theory of Elasticity, §255-258): with no
 * force in the rod, the internal moment is the applied couple C everywhere, and each vertex's
 * strain change is C in its own material frame over the stiffnesses,
 *   (Δκ1, Δκ2) = ℓ̄ B⁻¹ (C·d2, −C·d1),   Δm = ℓ̄ (C·t) / GJ   (integrated over the dual length ℓ̄),
 * however the rod is curved. The rod: a quarter circle of radius 1 on 40 uneven edges (central
 * angles in a 1 : 3 range, so the Voronoi lengths ℓ̄ differ from both edges by up to 50%),
 * anisotropic coupled bending B = (2, 0.3, 0.7) (principal axes off the frame), GJ = 0.9, section
 * scale 1.15 on every edge (B, GJ × s⁴). Clamped at its start; the couple is a force pair ±f on
 * the last edge's vertices, C = e × f at the solution: about the plane normal (in-plane bending,
 * and out-of-plane through the coupling), about the last edge's in-plane normal (out-of-plane
 * bending turning into torsion along the arc), and both. Small couples (end rotations ~1e-3 rad):
 * the linear relation holds to that order and to the discrete curvature's (φ/2)² ≈ 4e-4. */
static void curved_rod_under_end_couple(void **state)
{
    (void)state;
    enum { NE = 40 };
    const double R = 1.0, arc = CS_PI / 2, s = 1.15, GJ = 0.9, B[3] = {2.0, 0.3, 0.7};
    double psi[NE], sum = 0, pts[3 * (NE + 1)];
    cs_test_rng rng = {2718};
    for (int j = 0; j < NE; ++j) sum += psi[j] = cs_test_uniform(&rng, 0.5, 1.5);
    double a = 0;
    v3_set(pts, R, 0, 0);
    for (int j = 0; j < NE; ++j) {
        a += psi[j] * arc / sum;
        v3_set(pts + 3 * (j + 1), R * cos(a), R * sin(a), 0);
    }
    cs_rod_edge_props props[NE];
    for (int j = 0; j < NE; ++j) props[j] = (cs_rod_edge_props){1e6, {B[0], B[1], B[2]}, GJ, 0};
    cs_rod_def def = cs_rod_def_default();
    def.nv = NE + 1, def.rest_points = pts, def.props = props;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    int64_t n = cs_rod_nvars(rod), np = cs_rod_nparams(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *x = cs_malloc(sizeof(double) * (size_t)n);
    cs_rod_params_get(rod, p);
    for (int j = 0; j < NE; ++j) p[NE + 3 * (NE - 1) + j] = s;
    assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
    const double *lb = cs_rod_rest_lengths(rod), s4 = s * s * s * s;
    double lo = INFINITY, hi = 0;
    for (int i = 1; i < NE; ++i) {
        double v = 0.5 * (lb[i - 1] + lb[i]);
        lo = fmin(lo, fmin(v / lb[i - 1], v / lb[i])), hi = fmax(hi, fmax(v / lb[i - 1], v / lb[i]));
    }
    printf("    Voronoi length / edge length in [%.3f, %.3f]\n", lo, hi);
    /* rest frame of the last edge: t along it, d2 = +z (plane normal), d1 = d2 x t in the plane */
    double t_end[3], d1_end[3], d2_end[3];
    cs_rod_rest_state(rod, x);
    cs_rod_material_frame(rod, x, NE - 1, t_end, d1_end, d2_end);
    const double F = 2e-3 / lb[NE - 1]; /* couple 2e-3 N m */
    const char *names[3] = {"couple about the plane normal", "couple about the in-plane normal", "both"};
    double worst = 0;
    for (int c = 0; c < 3; ++c) {
        double f[3] = {0, 0, 0}, mf[3];
        if (c != 1) v3_axpy(f, F, d1_end, f); /* e x (F d1) = F l d2 */
        if (c != 0) v3_axpy(f, F, d2_end, f); /* e x (F d2) = -F l d1 */
        v3_scale(f, -1, mf);
        cs_rod_problem *pr = cs_rod_problem_create(rod, NULL);
        cs_rod_problem_clamp(pr, 0, NULL);
        cs_rod_problem_add_force(pr, NE, f, NULL);
        cs_rod_problem_add_force(pr, NE - 1, mf, NULL);
        cs_rod_rest_state(rod, x);
        assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
        cs_newton_report rep = solve(pr, x);
        assert_int_equal(rep.status, CS_OK);
        double e[3], C[3], Bi[3], det = B[0] * B[2] - B[1] * B[1];
        v3_sub(x + 3 * NE, x + 3 * (NE - 1), e);
        v3_cross(e, f, C);
        Bi[0] = B[2] / det, Bi[1] = -B[1] / det, Bi[2] = B[0] / det;
        double num = 0, den = 0;
        for (int64_t i = 1; i < NE; ++i) {
            double kappa[2], m, ta[3], tb[3], d1a[3], d1b[3], d2a[3], d2b[3], T[3], D1[3], D2[3];
            cs_rod_vertex_strain(rod, x, i, kappa, &m);
            cs_rod_material_frame(rod, x, i - 1, ta, d1a, d2a);
            cs_rod_material_frame(rod, x, i, tb, d1b, d2b);
            v3_add(ta, tb, T), v3_add(d1a, d1b, D1), v3_add(d2a, d2b, D2);
            v3_scale(T, 0.5, T), v3_scale(D1, 0.5, D1), v3_scale(D2, 0.5, D2);
            double l = 0.5 * (lb[i - 1] + lb[i]), u = v3_dot(C, D2), w = -v3_dot(C, D1);
            double pred[3] = {l * (Bi[0] * u + Bi[1] * w) / s4, l * (Bi[1] * u + Bi[2] * w) / s4,
                              l * v3_dot(C, T) / (GJ * s4)};
            double meas[3] = {kappa[0] - p[NE + 2 * (i - 1)], kappa[1] - p[NE + 2 * (i - 1) + 1], m};
            for (int k = 0; k < 3; ++k) num += (meas[k] - pred[k]) * (meas[k] - pred[k]), den += pred[k] * pred[k];
        }
        double err = sqrt(num / den);
        printf("    %s: |C| %.3e N m, %d iterations\n", names[c], v3_norm(C), rep.iterations);
        char label[96];
        snprintf(label, sizeof label, "strains vs l B^-1 C (%s)", names[c]);
        CS_CHECK_REL(label, err, 2e-3);
        worst = fmax(worst, err);
        cs_rod_problem_destroy(&pr);
    }
    cs_free(p), cs_free(x);
    cs_rod_destroy(&rod);
}

/* ---------------------------------------------------------------------------------------------
 * Michell's instability (J. H. Michell, "On the stability of a bent and twisted wire", Messenger
 * of Mathematics 19, 1889; A. Goriely, "Twisted elastic rings and the rediscoveries of Michell's
 * instability", J. Elasticity 84, 2006, §3): a naturally straight, isotropic ring (bending
 * stiffness B, twisting stiffness C) closed into a circle with total twist Tw is stable for
 * Tw < Tw_c = 2π√3 B/C and buckles out of its plane above. */

/* The twisted ring of nv vertices on the unit circle: rest curvature 0 (naturally straight) and
 * rest twist −Tw/nv at every stencil, so that the circle with θ = 0 (no twist of its own: a planar
 * ring's reference frames close up) carries the twist strain Tw in total. Stretching is stiff
 * (EA = 1e4 B): the inextensible rod of the closed form. */
static cs_rod *michell_ring(int64_t nv, double B, double C, double Tw)
{
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)nv);
    for (int64_t k = 0; k < nv; ++k) {
        double a = 2 * CS_PI * (double)k / (double)nv;
        v3_set(pts + 3 * k, cos(a), sin(a), 0);
        props[k] = (cs_rod_edge_props){1e4 * B, {B, 0, B}, C, 0};
    }
    cs_rod_def def = cs_rod_def_default();
    def.nv = nv, def.closed = true, def.rest_points = pts, def.props = props;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    int64_t np = cs_rod_nparams(rod), ne = cs_rod_nedges(rod), ni = cs_rod_nstencils(rod);
    double *p = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_params_get(rod, p);
    for (int64_t i = 0; i < ni; ++i) p[ne + 2 * i] = p[ne + 2 * i + 1] = 0, p[ne + 2 * ni + i] = -Tw / (double)nv;
    assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
    cs_free(p), cs_free(pts), cs_free(props);
    return rod;
}

/* Lowest eigenvalue of the Hessian reduced by 7 fixed variables that remove exactly the null space
 * of the free ring (3 translations, 3 rotations and the uniform turn of the material frames, which
 * costs nothing for an isotropic, naturally straight rod): vertex 0 at (1, 0, 0), the opposite
 * vertex's y and z, z of the vertex at (0, 1, 0), θ^0. A complement of the null space leaves the
 * sign of the lowest eigenvalue the stability of the ring. The circle is an equilibrium (its
 * symmetry); the gradient is checked. */
static double michell_lowest(int64_t nv, double B, double C, double Tw, double *gnorm)
{
    cs_rod *rod = michell_ring(nv, B, C, Tw);
    int64_t n = cs_rod_nvars(rod);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *g = cs_calloc((size_t)n, sizeof(double));
    bool *keep = cs_malloc(sizeof(bool) * (size_t)n);
    cs_rod_rest_state(rod, x);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    cs_rod_gradient_add(rod, x, g);
    *gnorm = 0;
    for (int64_t k = 0; k < n; ++k) *gnorm = fmax(*gnorm, fabs(g[k])), keep[k] = true;
    const int64_t fixed[7] = {0, 1, 2, 3 * (nv / 2) + 1, 3 * (nv / 2) + 2, 3 * (nv / 4) + 2, cs_rod_theta_index(rod, 0)};
    for (int k = 0; k < 7; ++k) keep[fixed[k]] = false;
    cs_sparse *h = cs_rod_hessian_pattern(rod, NULL);
    assert_non_null(h);
    cs_rod_hessian_add(rod, x, NULL, h);
    int64_t *map = NULL;
    cs_sparse *hr = cs_sparse_submatrix(h, keep, &map, NULL);
    assert_non_null(hr);
    cs_eigen *e = cs_eigen_create(NULL, NULL);
    double vals[2];
    assert_int_equal(cs_eigen_lowest(e, hr, NULL, 2, vals, NULL, NULL, NULL), CS_OK);
    cs_eigen_destroy(&e);
    cs_sparse_destroy(&hr), cs_sparse_destroy(&h);
    cs_free(map), cs_free(keep), cs_free(x), cs_free(g);
    cs_rod_destroy(&rod);
    return vals[0];
}

/* The critical twist of a ring of nv vertices with B/C = ratio by the sign change of the lowest
 * eigenvalue: bracketed at ±20 % of the closed form, then regula falsi with the Illinois step on
 * the eigenvalue, which is smooth in Tw. */
static double michell_critical_twist(int64_t nv, double ratio)
{
    const double B = 1.0, C = B / ratio, theory = 2 * CS_PI * sqrt(3.0) * B / C;
    double gn = 0, a = 0.8 * theory, b = 1.2 * theory, fa = michell_lowest(nv, B, C, a, &gn), fb;
    double g0 = gn;
    fb = michell_lowest(nv, B, C, b, &gn);
    printf("    %lld vertices, B/C = %.1f: lowest eigenvalue %.6e at 0.8 Tw_c, %.6e at 1.2 Tw_c (max |gradient| "
           "%.1e, %.1e)\n", (long long)nv, ratio, fa, fb, g0, gn);
    assert_true(fa > 0 && fb < 0);
    assert_true(g0 < 1e-10 && gn < 1e-10);
    int side = 0;
    double c = a;
    for (int it = 0; it < 40 && fabs(b - a) > 1e-10 * theory; ++it) {
        c = (a * fb - b * fa) / (fb - fa);
        double fc = michell_lowest(nv, B, C, c, &gn);
        if (fc == 0) break;
        if (fc > 0) {
            a = c, fa = fc;
            if (side == 1) fb *= 0.5;
            side = 1;
        } else {
            b = c, fb = fc;
            if (side == -1) fa *= 0.5;
            side = -1;
        }
    }
    printf("    %lld vertices, B/C = %.1f: critical twist %.9f rad, Michell 2 pi sqrt(3) B/C = %.9f rad\n",
           (long long)nv, ratio, c, theory);
    return c;
}

/* Two stiffness ratios B/C (1 and 0.6: Tw_c = 10.883 and 6.530 rad) on 128 vertices, and the
 * discretization's order from 64 to 128 vertices (measured errors 7.6e-3, 1.86e-3 for both ratios:
 * second order, as the discrete curvature and twist). */
static void michell_twisted_ring_instability(void **state)
{
    (void)state;
    const double ratios[2] = {1.0, 0.6};
    double err[2];
    for (int k = 0; k < 2; ++k) {
        double theory = 2 * CS_PI * sqrt(3.0) * ratios[k];
        err[k] = fabs(michell_critical_twist(128, ratios[k]) - theory) / theory;
        char label[96];
        snprintf(label, sizeof label, "Michell critical twist, B/C = %.1f, 128 vertices", ratios[k]);
        CS_CHECK_REL(label, err[k], 2e-3);
    }
    double theory = 2 * CS_PI * sqrt(3.0), e64 = fabs(michell_critical_twist(64, 1.0) - theory) / theory;
    double order = log2(e64 / err[0]);
    printf("    error 64 vertices %.3e, 128 vertices %.3e: order %.3f\n", e64, err[0], order);
    CS_CHECK_REL("convergence order 2 of the critical twist", fabs(order - 2) / 2, 0.03);
}

/* ---------------------------------------------------------------------------------------------
 * A pure end couple M bends a straight cantilever into a circular arc of curvature M/EI (Euler's
 * elastica under a terminal couple: Timoshenko & Gere, Theory of Elastic Stability, 1961, §1.11;
 * any strength-of-materials text for pure bending, M = EI κ). The couple (cs_rod_problem_add_couple)
 * turns the free end by three quarters of a turn, past the half turn where φ must be unwrapped,
 * reached in 6 load steps (cs_rod_problem_set_load_factor). Discretely each of the ne − 1 stencils turns by ψ with
 * B 2 tan(ψ/2)(1 + tan²(ψ/2)) / h = M (the derivative of ½ B (2 tan(ψ/2))²/h), so the integrated
 * curvature κ = 2 tan(ψ/2) over h misses M/EI by about κ²/4 = 5.7e-4, and the free end turns by
 * (ne − 1) ψ, ψ = 2 atan(κ/2), that is M (L − h)/EI (the clamp holds the first edge) less κ²/3 = 7.5e-4. */
static void end_couple_bends_strip_into_circle(void **state)
{
    (void)state;
    enum { NE = 100 };
    const double L = 1.0, EI = 0.5, h = L / NE, turn = 1.5 * CS_PI, M = EI * turn / (L - h);
    cs_rod *rod = straight_rod(NE, L, 1e6, EI, 0.4, 0);
    cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
    cs_rod_problem_clamp(p, 0, NULL);
    hold_in_plane(p, NE + 1);
    int64_t n = cs_rod_nvars(rod);
    double *x = cs_malloc(sizeof(double) * (size_t)n);
    cs_rod_rest_state(rod, x);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    const double m[3] = {0, 0, M};
    assert_int_equal(cs_rod_problem_add_couple(p, NE, m, NULL), CS_OK);
    const int steps = 6;
    int iterations = 0;
    for (int k = 1; k <= steps; ++k) {
        assert_int_equal(cs_rod_problem_set_load_factor(p, (double)k / steps, NULL), CS_OK);
        cs_newton_report rep = solve(p, x);
        assert_int_equal(rep.status, CS_OK);
        assert_true(rep.stable);
        iterations += rep.iterations;
    }
    double worst = 0, t[3], d1[3], d2[3];
    for (int64_t i = 1; i < NE; ++i) {
        double kappa[2], tw;
        cs_rod_vertex_strain(rod, x, i, kappa, &tw);
        worst = fmax(worst, fabs(hypot(kappa[0], kappa[1]) / h - M / EI) / (M / EI));
    }
    cs_rod_material_frame(rod, x, NE - 1, t, d1, d2);
    double phi = atan2(t[1], t[0]);
    if (phi < 0) phi += 2 * CS_PI; /* three quarters of a turn: the tangent points to −y */
    double work = -cs_rod_problem_load_energy(p, x);
    printf("    %d Newton iterations; end tangent turned %.9f rad (M (L - h)/EI = %.9f), couple work %.9f J "
           "(M phi = %.9f)\n", iterations, phi, turn, work, M * phi);
    CS_CHECK_REL("curvature vs M/EI at every vertex", worst, 6e-4);
    CS_CHECK_REL("end rotation vs M (L - h)/EI", fabs(phi - turn) / turn, 8e-4);
    CS_CHECK_REL("couple's work vs M times its rotation", fabs(work - M * phi) / (M * phi), 1e-12);
    cs_free(x);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
}

/* ---------------------------------------------------------------------------------------------
 * An L-frame with a rigid corner: a column of height H clamped at its foot, a beam of length L
 * joined rigidly at its top, a point load P at the beam's free end normal to it, in the frame's
 * plane. By the unit-load method (Castigliano), or superposing the cantilever under an end load
 * and under an end couple (Roark's Formulas for Stress and Strain, 7th ed., Table 8.1), the tip
 * deflects along P by
 *   δ = P L³/(3 EI) + P L² H / EI
 * (the beam as a cantilever, plus the column's end rotation P L H / EI carried over the lever L;
 * the column's own sway P L H²/(2 EI) is normal to P). One rod whose rest polyline has a right
 * angle: the corner vertex keeps the frame's angle as its rest curvature. The discrete frame is
 * too stiff by first order in h: the clamp holds the first edge, and the corner's stencil, which
 * spans h, resists turning 4 times as much as a straight one (d(2 tan(ψ/2))/dψ = 2 at ψ = 90°).
 * Measured 2.33e-2 with h = L/40 and 1.17e-2 with h = L/80; their Richardson extrapolation
 * 2 δ(h/2) − δ(h) removes that order and meets the closed form to 1.6e-6. Small load (δ/L = 1e-4).
 * Returns the tip deflection along P. */
static double l_frame_tip(int64_t n)
{
    const double H = 1.0, L = 1.0, EI = 2.0, h = L / (double)n;
    int64_t nv = 2 * n + 1;
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)(nv - 1));
    for (int64_t k = 0; k <= n; ++k) v3_set(pts + 3 * k, 0, (double)k * h, 0);
    for (int64_t k = 1; k <= n; ++k) v3_set(pts + 3 * (n + k), (double)k * h, H, 0);
    for (int64_t j = 0; j < nv - 1; ++j) props[j] = (cs_rod_edge_props){1e8 * EI, {EI, 0, EI}, EI, 0};
    cs_rod_def def = cs_rod_def_default();
    def.nv = nv, def.rest_points = pts, def.props = props;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
    cs_rod_problem_clamp(p, 0, NULL);
    hold_in_plane(p, nv);
    const double f[3] = {0, -2e-4, 0};
    cs_rod_problem_add_force(p, nv - 1, f, NULL);
    double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(rod));
    cs_rod_rest_state(rod, x);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    cs_newton_report rep = solve(p, x);
    assert_int_equal(rep.status, CS_OK);
    assert_true(rep.stable);
    double tip = H - x[3 * (nv - 1) + 1];
    cs_free(x), cs_free(pts), cs_free(props);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
    return tip;
}

static void l_frame_under_tip_load(void **state)
{
    (void)state;
    const double P = 2e-4, L = 1, H = 1, EI = 2, expected = P * L * L * L / (3 * EI) + P * L * L * H / EI;
    double t40 = l_frame_tip(40), t80 = l_frame_tip(80), extrapolated = 2 * t80 - t40;
    double e40 = fabs(t40 - expected) / expected, e80 = fabs(t80 - expected) / expected;
    printf("    tip deflection %.9e m (40 edges per member), %.9e m (80), extrapolated %.9e m; unit-load method "
           "%.9e m\n", t40, t80, extrapolated, expected);
    CS_CHECK_REL("L-frame tip, 80 edges per member", e80, 1.3e-2);
    CS_CHECK_REL("L-frame: first order in h (error ratio 40/80 edges vs 2)", fabs(e40 / e80 - 2) / 2, 1e-3);
    CS_CHECK_REL("L-frame tip, Richardson extrapolation", fabs(extrapolated - expected) / expected, 5e-6);
}

int test_rod_validation_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(euler_buckling_loads),
        cmocka_unit_test(column_buckles_past_euler_load),
        cmocka_unit_test(cantilever_large_deflection),
        cmocka_unit_test(torque_of_rod_twisted_between_clamps),
        cmocka_unit_test(cantilever_under_self_weight),
        cmocka_unit_test(curved_rod_under_end_couple),
        cmocka_unit_test(michell_twisted_ring_instability),
        cmocka_unit_test(end_couple_bends_strip_into_circle),
        cmocka_unit_test(l_frame_under_tip_load),
    };
    return cmocka_run_group_tests_name("rod_validation", tests, NULL, NULL);
}
