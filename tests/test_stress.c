/* Von Mises stress (the one definition, cshell/stress.h): closed forms on prescribed rod states
 * with uneven edges and a section scale s ≠ 1 (pure bending about each principal axis: σ = E κ s c,
 * Timoshenko & Gere, "Mechanics of Materials", §5.4; pure torsion of a circular shaft: τ_max = G τ r,
 * hence σ_v = √3 G τ r, ibid. §3.3), a twisted and curved rest shape that must be stress-free, and
 * a linkage whose segment stresses are those of its rods; the derivatives (vector-Jacobian
 * products with per-vertex weights, and the p-norm's gradient) against central differences on a
 * twisted helix rod and on a deployed linkage of curved beams. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/design_terms.h"
#include "cshell/linkage.h"
#include "cshell/rod.h"
#include "cshell/section.h"
#include "cshell/stress.h"
#include "design_grid.h"
#include "geom/vec3.h"

enum { NE = 24 };

/* Uneven edge lengths around h: h (0.5 + k-th pseudo-random in [0, 1)). */
static void uneven_lengths(double h, double *len)
{
    cs_test_rng rng = {0x9e3779b97f4a7c15ULL};
    for (int k = 0; k < NE; ++k) len[k] = h * cs_test_uniform(&rng, 0.5, 1.5);
}

/* A straight rest rod along x with the given edge lengths, d2 = +z, every edge's props p,
 * and every section scale set to s. */
static cs_rod *straight_rod(const double *len, cs_rod_edge_props p, double s)
{
    double pts[3 * (NE + 1)], d2[3] = {0, 0, 1};
    cs_rod_edge_props props[NE];
    v3_set(pts, 0, 0, 0);
    for (int k = 0; k < NE; ++k) {
        v3_set(pts + 3 * (k + 1), pts[3 * k] + len[k], 0, 0);
        props[k] = p;
    }
    cs_rod_def def = cs_rod_def_default();
    def.nv = NE + 1, def.rest_points = pts, def.rest_d2 = d2, def.props = props;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    int64_t np = cs_rod_nparams(rod);
    double *par = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_params_get(rod, par);
    for (int k = 0; k < NE; ++k) par[np - NE + k] = s;
    assert_int_equal(cs_rod_params_set(rod, par, NULL), CS_OK);
    cs_free(par);
    return rod;
}

static cs_section *make_section(cs_section_kind kind, double w, double h)
{
    cs_section_def d = cs_section_def_default();
    d.kind = kind, d.width = w, d.height = h, d.ellipse_segments = 400, d.mesh_size = 0.05;
    cs_section *sec = cs_section_create(&d, NULL);
    assert_non_null(sec);
    return sec;
}

/* Max relative deviation of the interior vertex stresses from expect. */
static double interior_error(const cs_rod *rod, const double *x, const cs_stress_material *m, double expect,
                             double *vm)
{
    cs_stress_material mat[NE];
    for (int k = 0; k < NE; ++k) mat[k] = *m;
    cs_error err;
    assert_int_equal(cs_rod_von_mises(rod, x, mat, vm, NULL, &err), CS_OK);
    double worst = 0;
    for (int i = 1; i < NE; ++i) worst = fmax(worst, fabs(vm[i] - expect) / expect);
    return worst;
}

/* An arc of radius R whose chords have the rod's rest lengths (no axial strain), in the plane
 * spanned by x and the unit axis b (y: bending about d1's normal, z: about the other axis). */
static void bend_to_arc(const cs_rod *rod, const double *len, double R, int plane_axis, double *x)
{
    double phi = 0;
    memset(x, 0, sizeof(double) * (size_t)cs_rod_nvars(rod));
    for (int k = 0; k < NE; ++k) {
        double a = 2 * asin(0.5 * len[k] / R);
        phi += a;
        x[3 * (k + 1)] = R * sin(phi);
        x[3 * (k + 1) + plane_axis] = R * (1 - cos(phi));
    }
    assert_int_equal(cs_rod_set_state((cs_rod *)rod, x, NULL), CS_OK);
}

static void stress_bending_closed_form(void **state)
{
    (void)state;
    double len[NE], R = 1.5, s = 1.3, E = 2e9, G = 7e8, a = 0.02, b = 0.006;
    uneven_lengths(2e-3, len);
    cs_section *sec = make_section(CS_SECTION_RECTANGLE, a, b);
    cs_rod_edge_props p = {1, {1, 0, 2}, 1, 0};
    cs_rod *rod = straight_rod(len, p, s);
    double x[4 * (NE + 1)], vm[NE + 1];
    cs_stress_material m = {sec, E, G};
    /* In the xy plane the curvature binormal is along d2 = z: κ1 = κb·d2, fibres at u = ±a/2. */
    bend_to_arc(rod, len, R, 1, x);
    CS_CHECK_REL("bending in the d1 plane vs E s a/(2R)", interior_error(rod, x, &m, E * s * 0.5 * a / R, vm), 1e-6);
    assert_true(vm[0] < 1e-9 * E && vm[NE] < 1e-9 * E);
    /* In the xz plane the binormal is along d1 = y: κ2 = -κb·d1, fibres at v = ±b/2. */
    bend_to_arc(rod, len, R, 2, x);
    CS_CHECK_REL("bending in the d2 plane vs E s b/(2R)", interior_error(rod, x, &m, E * s * 0.5 * b / R, vm), 1e-6);
    cs_rod_destroy(&rod);
    cs_section_destroy(&sec);
}

/* Bending in the d1 plane plus a different axial strain ε_j on every edge: the vertex value is
 * the rest-length-weighted mean of the edges' E (ε_j + s κ_i a/2), κ_i = 2 tan(φ_i/2)/ℓ̄_i. */
static void stress_bending_and_uneven_stretch(void **state)
{
    (void)state;
    double len[NE], chord[NE], eps[NE], R = 1.5, s = 1.3, E = 2e9, G = 7e8, a = 0.02, b = 0.006;
    uneven_lengths(2e-3, len);
    for (int k = 0; k < NE; ++k) eps[k] = 1e-3 * (1 + k % 3), chord[k] = len[k] * (1 + eps[k]);
    cs_section *sec = make_section(CS_SECTION_RECTANGLE, a, b);
    cs_rod *rod = straight_rod(len, (cs_rod_edge_props){1, {1, 0, 2}, 1, 0}, s);
    double x[4 * (NE + 1)], vm[NE + 1];
    bend_to_arc(rod, chord, R, 1, x);
    cs_stress_material mat[NE];
    for (int k = 0; k < NE; ++k) mat[k] = (cs_stress_material){sec, E, G};
    assert_int_equal(cs_rod_von_mises(rod, x, mat, vm, NULL, NULL), CS_OK);
    double worst = 0;
    for (int i = 1; i < NE; ++i) {
        double a0 = 2 * asin(0.5 * chord[i - 1] / R), a1 = 2 * asin(0.5 * chord[i] / R);
        double kappa = 2 * tan(0.25 * (a0 + a1)) / (0.5 * (len[i - 1] + len[i]));
        double s0 = E * (eps[i - 1] + s * kappa * 0.5 * a), s1 = E * (eps[i] + s * kappa * 0.5 * a);
        double expect = (len[i - 1] * s0 + len[i] * s1) / (len[i - 1] + len[i]);
        worst = fmax(worst, fabs(vm[i] - expect) / expect);
    }
    CS_CHECK_REL("bending + per-edge stretch vs weighted edge stresses", worst, 1e-8);
    CS_CHECK_REL("end vertex: its edge's axial stress", fabs(vm[0] - E * eps[0]) / (E * eps[0]), 1e-9);
    cs_rod_destroy(&rod);
    cs_section_destroy(&sec);
}

static void stress_torsion_closed_form(void **state)
{
    (void)state;
    double len[NE], s = 0.8, E = 2e9, G = 7e8, r = 0.004, tau = 0.7;
    uneven_lengths(2e-3, len);
    cs_section *sec = make_section(CS_SECTION_ELLIPSE, 2 * r, 2 * r);
    cs_rod_edge_props p = {1, {1, 0, 1}, 1, 0};
    cs_rod *rod = straight_rod(len, p, s);
    double x[4 * (NE + 1)], vm[NE + 1], arc = 0;
    cs_rod_rest_state(rod, x);
    for (int k = 0; k < NE; ++k) {
        x[cs_rod_theta_index(rod, k)] = tau * (arc + 0.5 * len[k]);
        arc += len[k];
    }
    cs_stress_material m = {sec, E, G};
    /* The twist rate (θ^i − θ^{i−1})/ℓ̄_i is exactly τ on uneven edges: the section's own maximum. */
    cs_section_strain e = {0, {0, 0}, tau * s};
    double exact = cs_section_max_von_mises(sec, E, G, &e);
    CS_CHECK_REL("torsion vs the section at strain τ s", interior_error(rod, x, &m, exact, vm), 1e-12);
    /* Against the shaft: √3 G τ s r, up to the polygon and P2 discretization of the section. */
    CS_CHECK_REL("torsion vs sqrt(3) G tau s r", interior_error(rod, x, &m, sqrt(3.0) * G * tau * s * r, vm), 1e-4);
    cs_rod_destroy(&rod);
    cs_section_destroy(&sec);
}

/* A helix rest shape (radius R, rise c per radian) with the rest twist 0.3 at every interior vertex;
 * closed: a saddle-shaped ring of the same NE + 1 vertices (height c sin 2t), NE + 1 edges, the rest
 * twist 0.3 at every vertex. */
static cs_rod *helix_or_ring(double R, double c, bool closed)
{
    double pts[3 * (NE + 1)], twist[NE + 1];
    cs_rod_edge_props props[NE + 1];
    for (int k = 0; k <= NE; ++k) {
        double t = closed ? 2 * CS_PI * k / (NE + 1) : 0.15 * k;
        v3_set(pts + 3 * k, R * cos(t), R * sin(t), closed ? c * sin(2 * t) : c * t);
    }
    for (int k = 0; k <= NE; ++k) props[k] = (cs_rod_edge_props){1, {1, 0, 3}, 1, 0};
    for (int k = 0; k <= NE; ++k) twist[k] = 0.3;
    cs_rod_def def = cs_rod_def_default();
    def.nv = NE + 1, def.closed = closed, def.rest_points = pts, def.props = props, def.rest_twist = twist;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    return rod;
}

static cs_rod *helix_rod(double R, double c) { return helix_or_ring(R, c, false); }

/* A helix rest shape with a non-zero rest twist: its rest state carries no stress, which needs the
 * per-edge rest curvatures (the edge frames differ by the twist). */
static void stress_twisted_rest_is_free(void **state)
{
    (void)state;
    double R = 0.05, c = 0.02;
    cs_rod *rod = helix_rod(R, c);
    cs_section *sec = make_section(CS_SECTION_RECTANGLE, 0.004, 0.001);
    cs_stress_material mat[NE];
    for (int k = 0; k < NE; ++k) mat[k] = (cs_stress_material){sec, 1e9, 4e8};
    double x[4 * (NE + 1)], vm[NE + 1], vmax;
    /* At rest θ = 0: the material frames are the rest frames, twisted by m̄ from edge to edge. */
    cs_rod_rest_state(rod, x);
    double kappa[2], m;
    cs_rod_vertex_strain(rod, x, 5, kappa, &m);
    assert_int_equal(cs_rod_von_mises(rod, x, mat, vm, &vmax, NULL), CS_OK);
    /* Scale: the bending stress of the helix itself, E κ c with κ ≈ R/(R² + c²). */
    double scale = 1e9 * (R / (R * R + c * c)) * 0.002;
    printf("    helix rest: total twist %.3f, max von Mises %.3e Pa (scale %.3e Pa)\n", m, vmax, scale);
    assert_true(vmax < 1e-9 * scale);
    cs_rod_destroy(&rod);
    cs_section_destroy(&sec);
}

/* Two crossing straight rods (one joint at the origin), deployed out of its rest opening. */
static cs_linkage *cross_linkage(void)
{
    double pos[3] = {0, 0, 0};
    cs_linkage_segment_def seg[4];
    double ends[4][3] = {{-0.1, -0.02, 0}, {0.1, 0.03, 0}, {0.02, -0.1, 0}, {-0.03, 0.1, 0}};
    for (int k = 0; k < 4; ++k) {
        seg[k] = cs_linkage_segment_def_default();
        seg[k].props = (cs_rod_edge_props){1e4, {1e-2, 0, 2e-2}, 1e-2, 0};
        seg[k].rod = k / 2;
        if (k % 2 == 0) seg[k].joint_end = 0, memcpy(seg[k].free_start, ends[k], sizeof ends[k]);
        else seg[k].joint_start = 0, memcpy(seg[k].free_end, ends[k], sizeof ends[k]);
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 1, def.joint_positions = pos, def.nsegments = 4, def.segments = seg, def.pin_joint = 0;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) fail_msg("%s", err.message);
    return lk;
}

static void stress_linkage_segments_are_rods(void **state)
{
    (void)state;
    cs_linkage *lk = cross_linkage();
    int64_t nq = cs_linkage_nvars(lk), ns = cs_linkage_nsegments(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)nq);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)nq);
    /* Bend and twist the free vertices a little, then accept that state (frames transported). */
    cs_test_rng rng = {42};
    for (int64_t i = 9; i < nq; ++i) q[i] += cs_test_uniform(&rng, -1e-3, 1e-3);
    q[6] += 0.2;
    assert_int_equal(cs_linkage_set_state(lk, q, NULL), CS_OK);
    cs_section *sec = make_section(CS_SECTION_RECTANGLE, 0.01, 0.003);
    cs_stress_material mat[4];
    for (int s = 0; s < 4; ++s) mat[s] = (cs_stress_material){sec, 1e9 * (1 + s), 4e8};
    int64_t nv = cs_linkage_von_mises_count(lk);
    double *vm = cs_malloc(sizeof(double) * (size_t)nv), vmax;
    assert_int_equal(cs_linkage_von_mises(lk, q, mat, vm, &vmax, NULL), CS_OK);
    int64_t off = 0;
    double worst = 0;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        int64_t n = cs_rod_nvertices(rod), ne = cs_rod_nedges(rod);
        cs_stress_material *em = cs_malloc(sizeof *em * (size_t)ne);
        double *rv = cs_malloc(sizeof(double) * (size_t)n), m;
        for (int64_t e = 0; e < ne; ++e) em[e] = mat[s];
        assert_int_equal(cs_rod_von_mises(rod, cs_linkage_segment_state(lk, s), em, rv, &m, NULL), CS_OK);
        for (int64_t i = 0; i < n; ++i) assert_true(rv[i] == vm[off + i]);
        worst = fmax(worst, m);
        off += n;
        cs_free(em), cs_free(rv);
    }
    printf("    %lld vertices, max von Mises %.4e Pa, equal to the segment rods'\n", (long long)nv, vmax);
    assert_true(vmax == worst && vmax > 1e3);
    mat[2].shear = NAN;
    cs_error err;
    assert_int_equal(cs_linkage_von_mises(lk, q, mat, vm, &vmax, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "segment 2"));
    cs_free(vm), cs_free(q);
    cs_section_destroy(&sec);
    cs_linkage_destroy(&lk);
}

/* ---------------------------------------------------------------------------------- */
/* Derivatives */

/* The section's maximum and its gradient in the strain: central differences at generic strains of
 * a rectangle and an ellipse, and on a tie (bending about one axis: a whole side of the
 * rectangle at the maximum), where the mean of the tied samples' gradients is the central difference
 * across the kink: 0 for the other curvature. */
static void stress_section_gradient(void **state)
{
    (void)state;
    cs_section *secs[2] = {make_section(CS_SECTION_RECTANGLE, 0.01, 0.002), make_section(CS_SECTION_ELLIPSE, 0.01, 0.004)};
    const cs_section_strain strains[2] = {{1e-4, {0.3, -1.1}, 0.4}, {-2e-4, {0.02, 0.7}, 1.3}};
    double E = 2e9, G = 8e8, worst = 0;
    for (int k = 0; k < 2; ++k)
        for (int t = 0; t < 2; ++t) {
            cs_section_strain g, e = strains[t];
            double v = cs_section_max_von_mises_grad(secs[k], E, G, &e, &g);
            assert_true(v == cs_section_max_von_mises(secs[k], E, G, &e));
            double *ge[4] = {&g.axial, &g.kappa[0], &g.kappa[1], &g.twist}, num = 0, den = 0;
            for (int c = 0; c < 4; ++c) {
                double h = c == 0 ? 1e-10 : 1e-7, f[2];
                for (int side = 0; side < 2; ++side) {
                    cs_section_strain et = e;
                    double *x[4] = {&et.axial, &et.kappa[0], &et.kappa[1], &et.twist};
                    *x[c] += side ? -h : h;
                    f[side] = cs_section_max_von_mises(secs[k], E, G, &et);
                }
                double fd = (f[0] - f[1]) / (2 * h);
                num += (fd - *ge[c]) * (fd - *ge[c]), den += fd * fd;
            }
            worst = fmax(worst, sqrt(num / den));
        }
    CS_CHECK_REL("section: gradient of the maximum vs central differences", worst, 2e-8);
    cs_section_strain tie = {1e-4, {0, 0.8}, 0}, g;
    double v = cs_section_max_von_mises_grad(secs[0], E, G, &tie, &g);
    printf("    tie on the bottom side: sigma %.6e Pa, d/dkappa1 %.3e (d/dkappa2 %.6e)\n", v, g.kappa[0], g.kappa[1]);
    CS_CHECK_REL("tie: d/dkappa1 (0 by symmetry) relative to d/dkappa2", fabs(g.kappa[0]) / fabs(g.kappa[1]), 1e-12);
    /* the bottom side v = −h/2 is the maximum: dσ/dκ2 = −E v = E h/2 */
    CS_CHECK_REL("tie: d/dkappa2 vs E h/2", fabs(g.kappa[1] - E * 0.001) / (E * 0.001), 1e-12);
    cs_section_strain zero = {0, {0, 0}, 0};
    assert_true(cs_section_max_von_mises_grad(secs[0], E, G, &zero, &g) == 0 && g.axial == 0 && g.kappa[1] == 0);
    for (int k = 0; k < 2; ++k) cs_section_destroy(&secs[k]);
}

/* Σ_v w_v σ_v of a rod at x (its stored frames). */
static double rod_weighted(const cs_rod *rod, const double *x, const cs_stress_material *mat, const double *w)
{
    double vm[NE + 1], f = 0;
    cs_error err;
    if (cs_rod_von_mises(rod, x, mat, vm, NULL, &err) != CS_OK) fail_msg("%s", err.message);
    for (int i = 0; i <= NE; ++i) f += w[i] * vm[i];
    return f;
}

/* A twisted helix (rest twist 0.3, uneven section scales, two materials; closed: the ring, whose
 * vertex 0 has both edges) stretched, bent and twisted off its rest state: Σ w_v ∂σ_v/∂x and ∂/∂p
 * against central differences along random directions (the largest error over the directions
 * relative to the largest central difference). The state has 4 (NE + 1) variables either
 * way (NE + 1 vertices; NE edges, or NE + 1 for the ring). */
static void rod_vjp_check(bool closed)
{
    cs_rod *rod = helix_or_ring(0.05, 0.02, closed);
    int64_t nx = cs_rod_nvars(rod), np = cs_rod_nparams(rod), ne = cs_rod_nedges(rod);
    assert_true(nx <= 4 * (NE + 1));
    double *p = cs_malloc(sizeof(double) * (size_t)np), *pt = cs_malloc(sizeof(double) * (size_t)np);
    cs_rod_params_get(rod, p);
    cs_test_rng rng = {77};
    for (int k = 0; k < ne; ++k) p[np - ne + k] = cs_test_uniform(&rng, 0.8, 1.25);
    assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
    cs_section *sec = make_section(CS_SECTION_RECTANGLE, 0.004, 0.001);
    cs_stress_material mat[NE + 1];
    for (int k = 0; k < ne; ++k) mat[k] = (cs_stress_material){sec, k % 2 ? 1e9 : 1.6e9, 4e8};
    /* stretched by 0.2 %, positions moved by up to 0.3 mm (edges ~ 8 mm), angles by up to 0.1 rad */
    double x[4 * (NE + 1)], xt[4 * (NE + 1)], w[NE + 1], gx[4 * (NE + 1)], dx[4 * (NE + 1)];
    cs_rod_rest_state(rod, x);
    for (int64_t a = 0; a < nx; ++a) x[a] = a < 3 * (NE + 1) ? 1.002 * x[a] + cs_test_uniform(&rng, -3e-4, 3e-4)
                                                          : cs_test_uniform(&rng, -0.1, 0.1);
    assert_int_equal(cs_rod_set_state(rod, x, NULL), CS_OK);
    for (int i = 0; i <= NE; ++i) w[i] = cs_test_uniform(&rng, 0.2, 1.0);
    double *gp = cs_calloc((size_t)np, sizeof(double)), *dp = cs_malloc(sizeof(double) * (size_t)np);
    memset(gx, 0, sizeof gx);
    cs_error err;
    assert_int_equal(cs_rod_von_mises_vjp(rod, x, mat, w, gx, gp, &err), CS_OK);
    double ex = 0, ep = 0, sx = 0, sp = 0; /* largest errors and |central differences| over the directions */
    for (int trial = 0; trial < 3; ++trial) {
        for (int64_t a = 0; a < nx; ++a)
            dx[a] = a < 3 * (NE + 1) ? cs_test_uniform(&rng, -1e-3, 1e-3) : cs_test_uniform(&rng, -0.1, 0.1);
        double h = 1e-6, gd = 0, f[2]; /* small: the section's maximum switches samples (stress.h) */
        for (int64_t a = 0; a < nx; ++a) gd += gx[a] * dx[a];
        for (int side = 0; side < 2; ++side) {
            for (int64_t a = 0; a < nx; ++a) xt[a] = x[a] + (side ? -h : h) * dx[a];
            f[side] = rod_weighted(rod, xt, mat, w);
        }
        double fd = (f[0] - f[1]) / (2 * h);
        printf("    x direction %d: VJP %.10e, central difference %.10e\n", trial, gd, fd);
        ex = fmax(ex, fabs(fd - gd)), sx = fmax(sx, fabs(fd));
        /* every rest quantity: lengths ±0.1 %, curvatures and twists ±0.01, scales ±1 % (relative steps) */
        for (int64_t k = 0; k < np; ++k) {
            bool rel = k < ne || k >= np - ne;
            dp[k] = rel ? p[k] * cs_test_uniform(&rng, -1e-3, 1e-3) : cs_test_uniform(&rng, -1e-2, 1e-2);
        }
        gd = 0;
        for (int64_t k = 0; k < np; ++k) gd += gp[k] * dp[k];
        h = 1e-5;
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < np; ++k) pt[k] = p[k] + (side ? -h : h) * dp[k];
            assert_int_equal(cs_rod_params_set(rod, pt, NULL), CS_OK);
            f[side] = rod_weighted(rod, x, mat, w);
        }
        assert_int_equal(cs_rod_params_set(rod, p, NULL), CS_OK);
        fd = (f[0] - f[1]) / (2 * h);
        printf("    p direction %d: VJP %.10e, central difference %.10e\n", trial, gd, fd);
        ep = fmax(ep, fabs(fd - gd)), sp = fmax(sp, fabs(fd));
    }
    ex /= sx, ep /= sp; /* relative to the largest: a direction of small derivative is not a worse one */
    CS_CHECK_REL(closed ? "ring: sum w dsigma/dx vs central differences" : "rod: sum w dsigma/dx vs central differences",
                 ex, 5e-9);
    CS_CHECK_REL(closed ? "ring: sum w dsigma/dp vs central differences" : "rod: sum w dsigma/dp vs central differences",
                 ep, 5e-8);
    w[3] = NAN;
    assert_int_equal(cs_rod_von_mises_vjp(rod, x, mat, w, gx, gp, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    cs_free(p), cs_free(pt), cs_free(gp), cs_free(dp);
    cs_rod_destroy(&rod);
    cs_section_destroy(&sec);
}

static void stress_rod_vjp_matches_finite_differences(void **state)
{
    (void)state;
    rod_vjp_check(false);
    rod_vjp_check(true);
}

/* A 3 x 3 grid of curved beams (tests/design_grid.h), deployed from 70 to 90 degrees. */
static cs_linkage *deployed_grid(void)
{
    cs_test_design_grid_def gd = cs_test_design_grid_def_default();
    gd.jitter = 0.05, gd.offset = 0.1;
    gd.options.edges_per_segment = 6;
    cs_test_design_grid g;
    cs_test_design_grid_build(&gd, &g);
    const cs_rod_edge_props props = {2e9 * 2e-5, {2e9 * 6.7e-12, 0, 2e9 * 1.7e-10}, 8e8 * 2.5e-11, 0};
    cs_design_linkage dl;
    assert_int_equal(cs_design_to_linkage_def(g.d, g.q, &props, &dl, NULL), CS_OK);
    dl.def.average_angle = true, dl.def.pin_joint = 4; /* the middle joint: no rigid motion */
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&dl.def, &err);
    if (!lk) fail_msg("%s", err.message);
    cs_design_linkage_free(&dl);
    cs_test_design_grid_free(&g);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_deploy_def dd = cs_deploy_def_default();
    dd.target_angle = 90 * CS_DEG, dd.steps = 6, dd.perturbation = 1e-3;
    if (cs_linkage_deploy(lk, q, &dd, NULL, &err) != CS_OK) fail_msg("deploy: %s", err.message);
    /* The free grid opens in its plane, where the sections' maxima tie along whole sides (bending
     * about one axis only): moved off it (positions by 1 mm, angles by 1e-3 rad, joint edges by 1e-4
     * of their length) and accepted, the state is generic. */
    cs_test_rng rng = {5};
    for (int64_t i = 0; i < n; ++i) {
        bool len = i < 9 * cs_linkage_njoints(lk) && i % 9 >= 7;
        q[i] += len ? q[i] * cs_test_uniform(&rng, -1e-4, 1e-4) : cs_test_uniform(&rng, -1e-3, 1e-3);
    }
    assert_int_equal(cs_linkage_set_state(lk, q, NULL), CS_OK);
    cs_free(q);
    return lk;
}

/* f = Σ w σ (w not NULL) or the p-norm of the linkage at q. */
static double linkage_stress(cs_linkage *lk, const double *q, const cs_stress_material *mat, const double *w,
                             double exponent)
{
    double f = 0;
    cs_error err;
    if (!w) {
        if (cs_linkage_von_mises_pnorm(lk, q, mat, exponent, &f, NULL, NULL, NULL, &err) != CS_OK)
            fail_msg("%s", err.message);
        return f;
    }
    int64_t nv = cs_linkage_von_mises_count(lk);
    double *vm = cs_malloc(sizeof(double) * (size_t)nv);
    if (cs_linkage_von_mises(lk, q, mat, vm, NULL, &err) != CS_OK) fail_msg("%s", err.message);
    for (int64_t i = 0; i < nv; ++i) f += w[i] * vm[i];
    cs_free(vm);
    return f;
}

/* Central differences of f along dq (states around the accepted q, its frames kept) and along dp. */
static void linkage_fd(cs_linkage *lk, const cs_stress_material *mat, const double *w, double exponent,
                       const double *gq, const double *gp, cs_test_rng *rng, double *eq, double *ep)
{
    int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk), nj = cs_linkage_njoints(lk);
    const double *q = cs_linkage_state(lk);
    double *qt = cs_malloc(sizeof(double) * (size_t)n), *d = cs_malloc(sizeof(double) * (size_t)n);
    double *p = cs_malloc(sizeof(double) * (size_t)np), *pt = cs_malloc(sizeof(double) * (size_t)np);
    double *dp = cs_malloc(sizeof(double) * (size_t)np);
    cs_linkage_params_get(lk, p);
    int64_t N = cs_rod_nedges(cs_linkage_segment_rod(lk, 0)), blk = 5 * N - 3;
    *eq = *ep = 0;
    for (int trial = 0; trial < 3; ++trial) {
        /* every variable, ᾱ, joint rotations, angles and joint-edge lengths included (the joint-edge
         * lengths by 1e-5 of their own size) */
        for (int64_t i = 0; i < n; ++i) {
            bool len = i < 9 * nj && i % 9 >= 7;
            d[i] = len ? q[i] * cs_test_uniform(rng, -1e-2, 1e-2) : cs_test_uniform(rng, -1e-2, 1e-2);
        }
        double h = 1e-6, gd = 0, f[2];
        for (int64_t i = 0; i < n; ++i) gd += gq[i] * d[i];
        for (int side = 0; side < 2; ++side) {
            for (int64_t i = 0; i < n; ++i) qt[i] = q[i] + (side ? -h : h) * d[i];
            f[side] = linkage_stress(lk, qt, mat, w, exponent);
        }
        double fd = (f[0] - f[1]) / (2 * h);
        printf("    q direction %d: %.10e, central difference %.10e\n", trial, gd, fd);
        *eq = fmax(*eq, fabs(fd - gd) / fabs(fd));
        for (int64_t k = 0; k < np; ++k) {
            int64_t r = k % blk;
            bool rel = r < N || r >= 4 * N - 3; /* rest lengths and section scales */
            dp[k] = rel ? p[k] * cs_test_uniform(rng, -1e-3, 1e-3) : cs_test_uniform(rng, -1e-2, 1e-2);
        }
        gd = 0;
        for (int64_t k = 0; k < np; ++k) gd += gp[k] * dp[k];
        h = 1e-5;
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < np; ++k) pt[k] = p[k] + (side ? -h : h) * dp[k];
            assert_int_equal(cs_linkage_params_set(lk, pt, NULL), CS_OK);
            f[side] = linkage_stress(lk, q, mat, w, exponent);
        }
        assert_int_equal(cs_linkage_params_set(lk, p, NULL), CS_OK);
        fd = (f[0] - f[1]) / (2 * h);
        printf("    p direction %d: %.10e, central difference %.10e\n", trial, gd, fd);
        *ep = fmax(*ep, fabs(fd - gd) / fabs(fd));
    }
    cs_free(qt), cs_free(d), cs_free(p), cs_free(pt), cs_free(dp);
}

/* The linkage's VJP in q (joint maps and average-angle variables) and in p, and the p-norm's gradient,
 * against central differences on a deployed grid whose rest twists and section scales were moved off
 * their design values (so that every term of ∂σ/∂p is exercised). */
static void stress_linkage_gradients_match_finite_differences(void **state)
{
    (void)state;
    cs_linkage *lk = deployed_grid();
    int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk), ns = cs_linkage_nsegments(lk);
    int64_t nv = cs_linkage_von_mises_count(lk), N = cs_rod_nedges(cs_linkage_segment_rod(lk, 0)), blk = 5 * N - 3;
    double *p = cs_malloc(sizeof(double) * (size_t)np);
    cs_linkage_params_get(lk, p);
    cs_test_rng rng = {21};
    for (int64_t k = 0; k < np; ++k) {
        int64_t r = k % blk;
        if (r >= 3 * N - 2 && r < 4 * N - 3) p[k] = cs_test_uniform(&rng, -0.05, 0.05); /* rest twists */
        if (r >= 4 * N - 3) p[k] = cs_test_uniform(&rng, 0.85, 1.15);                   /* section scales */
    }
    assert_int_equal(cs_linkage_params_set(lk, p, NULL), CS_OK);
    cs_section *sec = make_section(CS_SECTION_RECTANGLE, 0.01, 0.002);
    cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)ns);
    for (int64_t s = 0; s < ns; ++s) mat[s] = (cs_stress_material){sec, s % 3 ? 2e9 : 2.5e9, 8e8};
    double *w = cs_malloc(sizeof(double) * (size_t)nv), *gq = cs_malloc(sizeof(double) * (size_t)n);
    double *gp = cs_malloc(sizeof(double) * (size_t)np), eq, ep, S, m;
    for (int64_t i = 0; i < nv; ++i) w[i] = cs_test_uniform(&rng, 0.2, 1.0);
    const double *q = cs_linkage_state(lk);
    cs_error err;
    assert_int_equal(cs_linkage_von_mises_vjp(lk, q, mat, w, gq, gp, &err), CS_OK);
    printf("    %lld variables, %lld rest parameters, %lld stress vertices\n", (long long)n, (long long)np, (long long)nv);
    /* the q steps (1e-8 in every variable) sit between the sections' switching samples (larger steps:
     * errors 6e-4 at 1e-7) and round-off (the axial strains' cancellation l/l̄ − 1: 1.3e-5 at 1e-9) */
    linkage_fd(lk, mat, w, 0, gq, gp, &rng, &eq, &ep);
    CS_CHECK_REL("linkage: sum w dsigma/dq vs central differences", eq, 2e-6);
    CS_CHECK_REL("linkage: sum w dsigma/dp vs central differences", ep, 1e-7);
    assert_int_equal(cs_linkage_von_mises_pnorm(lk, q, mat, 8, &S, &m, gq, gp, &err), CS_OK);
    printf("    p-norm (p = 8) %.6e Pa, max %.6e Pa\n", S, m);
    linkage_fd(lk, mat, NULL, 8, gq, gp, &rng, &eq, &ep);
    CS_CHECK_REL("p-norm: dS/dq vs central differences", eq, 5e-8);
    CS_CHECK_REL("p-norm: dS/dp vs central differences", ep, 2e-8);
    /* gradients need an accepted state */
    double *qt = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(qt, q, sizeof(double) * (size_t)n);
    qt[cs_linkage_joint_var(lk, 0) + CS_LINKAGE_OMEGA] = 1e-3;
    assert_int_equal(cs_linkage_von_mises_vjp(lk, qt, mat, w, gq, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    cs_free(qt), cs_free(p), cs_free(mat), cs_free(w), cs_free(gq), cs_free(gp);
    cs_section_destroy(&sec);
    cs_linkage_destroy(&lk);
}

int test_stress_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(stress_bending_closed_form),
        cmocka_unit_test(stress_bending_and_uneven_stretch),
        cmocka_unit_test(stress_torsion_closed_form),
        cmocka_unit_test(stress_twisted_rest_is_free),
        cmocka_unit_test(stress_linkage_segments_are_rods),
        cmocka_unit_test(stress_section_gradient),
        cmocka_unit_test(stress_rod_vjp_matches_finite_differences),
        cmocka_unit_test(stress_linkage_gradients_match_finite_differences),
    };
    return cmocka_run_group_tests_name("stress", tests, NULL, NULL);
}
