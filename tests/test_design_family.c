/* Design families (thesis chapter 4): lattices, annuli and rings accepted by the design and
 * linkage builders; Möbius conformality; harmonic maps (injective on convex polygons, linear
 * precision); Boundary First Flattening against the identity and an exact Möbius map; RBF
 * points against the closed form; topology edits; opening-angle distributions. */
#include "test_util.h"
#include "layout_check.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/design_family.h"
#include "cshell/linkage.h"

/* cs_design_create + cs_design_to_linkage_def + cs_linkage_create accept L; energy ~ 0. */
static void check_linkage(const cs_layout *L, const char *label) { (void)cs_test_flat_linkage(L, label); }

static double tri_signed_area(const double *xy, const int64_t *t)
{
    const double *a = xy + 2 * t[0], *b = xy + 2 * t[1], *c = xy + 2 * t[2];
    return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

static void design_family_lattices(void **state)
{
    (void)state;
    cs_error err;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = 6, ld.ny = 5, ld.dx = 1.0, ld.dy = 0.7, ld.rotation = 0.3;
    cs_layout L;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 30);
    assert_int_equal(L.ncurves, 11);
    assert_int_equal(cs_layout_nsegments(&L), 5 * 5 + 6 * 4);
    assert_int_equal(L.ntris, 2 * 5 * 4);
    for (int64_t t = 0; t < L.ntris; ++t) assert_true(tri_signed_area(L.xy, L.tris + 3 * t) > 0);
    check_linkage(&L, "rect lattice 6x5");
    cs_angle_stats as;
    assert_int_equal(cs_layout_opening_angles(&L, NULL, 8, &as, &err), CS_OK);
    printf("    rect lattice: %lld joints, angles [%.15f, %.15f] (π/2 = %.15f)\n", (long long)as.njoints, as.min, as.max, CS_PI / 2);
    assert_int_equal(as.njoints, 30);
    assert_true(fabs(as.min - CS_PI / 2) < 1e-9 && fabs(as.max - CS_PI / 2) < 1e-9);
    assert_int_equal(as.hist[3] + as.hist[4], 30); /* at the bin edge π/2, up to round-off */
    cs_angle_stats_free(&as);
    cs_layout_free(&L);

    ld.nx = 7, ld.ny = 6, ld.rhombic = true, ld.dx = 1.0, ld.dy = 0.6, ld.rotation = 0;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 21);
    for (int64_t t = 0; t < L.ntris; ++t) assert_true(tri_signed_area(L.xy, L.tris + 3 * t) > 0);
    int64_t loop[64];
    assert_true(cs_mesh_boundary_loop(L.nnodes, L.ntris, L.tris, loop) > 0);
    check_linkage(&L, "rhombic lattice 7x6");
    assert_int_equal(cs_layout_opening_angles(&L, NULL, 8, &as, &err), CS_OK);
    double expect = 2 * atan2(0.6, 1.0); /* from the +x+y diagonal to the +x-y one, mod π */
    expect = CS_PI - expect;
    printf("    rhombic lattice: %lld joints, angles [%.12f, %.12f], expected %.12f\n", (long long)as.njoints, as.min, as.max, expect);
    assert_true(fabs(as.min - expect) < 1e-9 && fabs(as.max - expect) < 1e-9);
    cs_angle_stats_free(&as);
    cs_layout_free(&L);
}

/* max |r - r_ring| over the sampled ring curves (family 0) of an annulus */
static double annulus_ring_deviation(const cs_layout *L, const cs_annulus_def *ad)
{
    cs_design_def dd = cs_layout_design_def(L, NULL);
    cs_design *d = cs_design_create(&dd, NULL);
    assert_non_null(d);
    double *q = cs_malloc(sizeof(double) * (size_t)cs_design_nvars(d)), *P = cs_malloc(sizeof(double) * (size_t)cs_design_nsamples(d));
    cs_layout_q(L, q);
    assert_int_equal(cs_design_sample(d, q, P, NULL, NULL), CS_OK);
    int64_t np = cs_design_segment_npoints(d);
    double dev = 0;
    for (int64_t c = 0; c < L->ncurves; ++c) {
        if (L->family[c] != 0) continue;
        double r0 = hypot(L->xy[2 * L->curve_nodes[L->curve_start[c]]], L->xy[2 * L->curve_nodes[L->curve_start[c]] + 1]);
        for (int64_t s = L->curve_start[c] - c; s < L->curve_start[c + 1] - c - 1; ++s)
            for (int64_t j = 0; j < np; ++j) dev = fmax(dev, fabs(hypot(P[2 * (np * s + j)], P[2 * (np * s + j) + 1]) - r0));
    }
    (void)ad;
    cs_free(q), cs_free(P);
    cs_design_destroy(&d);
    return dev;
}

static void design_family_annulus(void **state)
{
    (void)state;
    cs_error err;
    cs_annulus_def ad = cs_annulus_def_default();
    cs_layout L;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 12 * 4 + 2 * 4);
    check_linkage(&L, "annulus, seam stubs");
    double dev = annulus_ring_deviation(&L, &ad);
    printf("    ring curves off their circles (k = 1): %.3e m (tol 2e-3 of r = 1..2)\n", dev);
    assert_true(dev < 2e-3);
    cs_layout_free(&L);
    ad.control_points = 3;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    dev = annulus_ring_deviation(&L, &ad);
    printf("    ring curves off their circles (k = 3): %.3e m (tol 2e-4)\n", dev);
    assert_true(dev < 2e-4);
    cs_layout_free(&L);
    ad.control_points = 1, ad.seam_stub = 0;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 48);
    check_linkage(&L, "annulus, seam open");
    cs_layout_free(&L);
    ad.rhombic = true, ad.nangular = 16, ad.nrings = 5;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 8 * 5);
    check_linkage(&L, "annulus, rhombic");
    cs_angle_stats as;
    assert_int_equal(cs_layout_opening_angles(&L, NULL, 10, &as, &err), CS_OK);
    printf("    rhombic annulus angles: min %.4f max %.4f range %.4f\n", as.min, as.max, as.range);
    assert_true(as.min > 0.2 && as.max < CS_PI - 0.2);
    cs_angle_stats_free(&as);
    cs_layout_free(&L);
    ad.nangular = 15;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_ERR_INVALID);
}

static double theta_quad(double s, void *ctx)
{
    (void)ctx;
    return 0.4 * s + 1.6 * s * s;
}

static void design_family_ring(void **state)
{
    (void)state;
    cs_error err;
    cs_ring_def rd = cs_ring_def_default(); /* θ = π/2 s, 8 copies: joints at θ = 0, π/8, …, π/2 */
    cs_layout L;
    assert_int_equal(cs_layout_ring(&rd, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 5 * 8);
    assert_int_equal(L.ncurves, 16);
    double worst = 0;
    for (int64_t m = 0; m < 5; ++m) { /* radius r(s_m) with θ(s_m) = π m / 8 → s_m = m / 4 */
        double r = hypot(L.xy[2 * (m * 8)], L.xy[2 * (m * 8) + 1]);
        worst = fmax(worst, fabs(r - (1 + 2 * (double)m / 4)));
    }
    printf("    Archimedean ring: joint radii error %.2e (tol 1e-12)\n", worst);
    assert_true(worst < 1e-12);
    check_linkage(&L, "ring, linear twist");
    cs_layout_free(&L);
    rd.theta = theta_quad, rd.ncopies = 6, rd.control_points = 2;
    assert_int_equal(cs_layout_ring(&rd, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 4 * 6); /* floor(6 · 2 / π) + 1 = 4 joints per curve */
    check_linkage(&L, "ring, quadratic twist");
    cs_angle_stats as;
    assert_int_equal(cs_layout_opening_angles(&L, NULL, 6, &as, &err), CS_OK);
    printf("    ring angles: min %.4f max %.4f mean %.4f\n", as.min, as.max, as.mean);
    assert_true(as.range > 0.1);
    cs_angle_stats_free(&as);
    cs_layout_free(&L);
}

/* The total-size bound (CS_LAYOUT_MAX_NODES, CS_LAYOUT_MAX_SEGMENTS): families just inside it
 * build, with exactly the counts the bound is checked on; one step beyond is refused up front. */
static void design_family_size_bound(void **state)
{
    (void)state;
    cs_error err;
    cs_layout L;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = 100, ld.ny = 100; /* 10000 nodes, 19800 segments */
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 10000);
    assert_int_equal(cs_layout_nsegments(&L), 19800);
    cs_layout_free(&L);
    ld.nx = 10000, ld.ny = 10000;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "lattice: 10000 x 10000 grid points give 100000000 nodes and 199980000 segments; "
                                     "a layout has at most 10000 nodes and 20000 segments");
    assert_null(L.xy);
    ld.rhombic = true, ld.nx = ld.ny = 141; /* 9941 nodes, 19600 segments */
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 9941);
    assert_int_equal(cs_layout_nsegments(&L), 140 * 140);
    cs_layout_free(&L);
    ld.nx = ld.ny = 142;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_ERR_INVALID);
    cs_annulus_def ad = cs_annulus_def_default();
    ad.nangular = 100, ad.nrings = 98; /* 9800 + 196 stub nodes */
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 100 * 98 + 2 * 98);
    assert_int_equal(cs_layout_nsegments(&L), 98 * 101 + 100 * 97);
    cs_layout_free(&L);
    ad.seam_stub = 0; /* no stubs: 9800 nodes, rings of 99 segments */
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 100 * 98);
    assert_int_equal(cs_layout_nsegments(&L), 98 * 99 + 100 * 97);
    cs_layout_free(&L);
    ad.seam_stub = 0.25, ad.nrings = 100;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "annulus: 100 joints on each of 100 rings give 10200 nodes"));
    ad.rhombic = true, ad.nangular = 200; /* spirals: 100 joints per ring, 200 curves of 99 segments */
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 10000);
    assert_int_equal(cs_layout_nsegments(&L), 19800);
    cs_layout_free(&L);
    ad.nangular = 202;
    assert_int_equal(cs_layout_annulus(&ad, &L, &err), CS_ERR_INVALID);
    cs_ring_def rd = cs_ring_def_default(); /* twist π/2: n/2 + 1 joints per copy */
    rd.ncopies = 140;
    assert_int_equal(cs_layout_ring(&rd, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, 71 * 140);
    assert_int_equal(cs_layout_nsegments(&L), 2 * 140 * 70);
    cs_layout_free(&L);
    rd.ncopies = 142;
    assert_int_equal(cs_layout_ring(&rd, &L, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "ring: 142 copies crossing 72 times give 10224 nodes"));
}

/* ---------------------------------------------------------------------------------- */

static void design_family_mobius_conformal(void **state)
{
    (void)state;
    cs_error err;
    cs_mobius_def md = cs_mobius_def_default();
    md.height = 0.4, md.radius = 1.5, md.centre[0] = 0.1;
    double pts[6] = {0.3, -0.2, -1.0, 0.5, 2.0, 1.5}, out[6];
    assert_int_equal(cs_mobius_map(&md, 3, pts, out, &err), CS_OK);
    double id = 0;
    for (int i = 0; i < 6; ++i) id = fmax(id, fabs(out[i] - pts[i]));
    printf("    no rotation: |M(x) - x| %.2e (tol 1e-13)\n", id);
    assert_true(id < 1e-13);
    md.rot_x = 0.35, md.rot_y = -0.25;
    cs_test_rng rng = {11};
    double worst = 0, smin = 1e300, smax = 0;
    const double h = 1e-5;
    for (int k = 0; k < 50; ++k) {
        double x[2] = {cs_test_uniform(&rng, -1.5, 1.5), cs_test_uniform(&rng, -1.5, 1.5)}, J[4];
        for (int c = 0; c < 2; ++c) {
            double p[4] = {x[0], x[1], x[0], x[1]}, o[4];
            p[c] += h, p[2 + c] -= h;
            assert_int_equal(cs_mobius_map(&md, 2, p, o, &err), CS_OK);
            J[c] = (o[0] - o[2]) / (2 * h), J[2 + c] = (o[1] - o[3]) / (2 * h); /* J[row*2+col] */
        }
        double sc = hypot(J[0], J[2]);
        worst = fmax(worst, (fabs(J[0] - J[3]) + fabs(J[1] + J[2])) / sc);
        smin = fmin(smin, sc), smax = fmax(smax, sc);
    }
    printf("    Jacobian vs scaled rotation: defect %.2e (tol 5e-10), scale %.4f .. %.4f\n", worst, smin, smax);
    assert_true(worst < 5e-10);
    assert_true(smax / smin > 1.2); /* not a similarity: distances change non-uniformly */
    /* joint angles: chord-limit tangents (central differences of the neighbours) at the
     * interior joints of a square lattice, change under the map → 0 as O(h²) */
    double change[2];
    for (int lev = 0; lev < 2; ++lev) {
        cs_lattice_def ld = cs_lattice_def_default();
        ld.nx = ld.ny = lev ? 21 : 11, ld.dx = ld.dy = 1.0 / (double)(ld.nx - 1), ld.origin[0] = ld.origin[1] = -0.5;
        cs_layout L;
        assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
        double *y = cs_malloc(sizeof(double) * 2 * (size_t)L.nnodes);
        assert_int_equal(cs_mobius_map(&md, L.nnodes, L.xy, y, &err), CS_OK);
        int64_t n = ld.nx;
        change[lev] = 0;
        for (int64_t j = 1; j + 1 < n; ++j)
            for (int64_t i = 1; i + 1 < n; ++i) {
                int64_t e = j * n + i + 1, w = j * n + i - 1, no = (j + 1) * n + i, so = (j - 1) * n + i;
                double a0 = atan2(y[2 * no + 1] - y[2 * so + 1], y[2 * no] - y[2 * so]) -
                            atan2(y[2 * e + 1] - y[2 * w + 1], y[2 * e] - y[2 * w]);
                change[lev] = fmax(change[lev], fabs(remainder(a0 - CS_PI / 2, 2 * CS_PI)));
            }
        if (lev == 1) { /* design opening angles before and after (splines, remapped offsets) */
            cs_angle_stats a, b;
            assert_int_equal(cs_layout_opening_angles(&L, NULL, 8, &a, &err), CS_OK);
            cs_layout_edit ed = {0};
            ed.kind = CS_EDIT_MOBIUS, ed.mobius = md;
            assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
            assert_int_equal(cs_layout_opening_angles(&L, NULL, 8, &b, &err), CS_OK);
            double dmax = 0;
            for (int64_t q = 0; q < a.njoints; ++q) dmax = fmax(dmax, fabs(a.angles[q] - b.angles[q]));
            double dmin = 1e300, dmx = 0; /* inter-joint distances change */
            for (int64_t q = 0; q + 1 < n; ++q) {
                double dd = hypot(L.xy[2 * (q + 1)] - L.xy[2 * q], L.xy[2 * (q + 1) + 1] - L.xy[2 * q + 1]) / ld.dx;
                dmin = fmin(dmin, dd), dmx = fmax(dmx, dd);
            }
            printf("    design opening angles after the map: max change %.2e rad (tol 5e-3), distance ratios %.3f .. %.3f\n",
                   dmax, dmin, dmx);
            assert_true(dmax < 5e-3);
            assert_true(dmx / dmin > 1.05);
            check_linkage(&L, "Möbius lattice 21x21");
            cs_angle_stats_free(&a), cs_angle_stats_free(&b);
        }
        cs_free(y);
        cs_layout_free(&L);
    }
    printf("    chord-limit joint angle change: h = 0.1 %.3e, h = 0.05 %.3e, ratio %.2f (O(h²): ~4)\n", change[0], change[1],
           change[0] / change[1]);
    assert_true(change[0] / change[1] > 3.5 && change[1] < 2e-3);
}

/* ---------------------------------------------------------------------------------- */

static double point_segment_distance(const double *p, const double *a, const double *b)
{
    double e[2] = {b[0] - a[0], b[1] - a[1]}, t = ((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / (e[0] * e[0] + e[1] * e[1]);
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    return hypot(p[0] - a[0] - t * e[0], p[1] - a[1] - t * e[1]);
}

static void design_family_harmonic(void **state)
{
    (void)state;
    cs_error err;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = ld.ny = 9, ld.dx = ld.dy = 0.25;
    cs_layout L;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    double *out = cs_malloc(sizeof(double) * 2 * (size_t)L.nnodes);
    /* linear precision: the lattice onto its own square boundary is the identity */
    double sq[8] = {0, 0, 2, 0, 2, 2, 0, 2};
    for (int w = 0; w < 2; ++w) {
        assert_int_equal(cs_harmonic_map(L.nnodes, L.xy, L.ntris, L.tris, 4, sq, (cs_harmonic_weights)w, out, &err), CS_OK);
        double id = 0;
        for (int64_t i = 0; i < 2 * L.nnodes; ++i) id = fmax(id, fabs(out[i] - L.xy[i]));
        printf("    %s weights, own boundary: |f(x) - x| %.2e (tol 1e-12)\n", w ? "mean value" : "cotangent", id);
        assert_true(id < 1e-12);
    }
    /* convex irregular hexagon: every triangle stays positively oriented, boundary on it */
    double hex[12] = {0, 0, 3, -0.5, 4.5, 1.0, 4.0, 3.0, 1.0, 3.5, -0.8, 1.6};
    int64_t loop[64], nb = cs_mesh_boundary_loop(L.nnodes, L.ntris, L.tris, loop);
    assert_int_equal(nb, 32);
    for (int w = 0; w < 2; ++w) {
        assert_int_equal(cs_harmonic_map(L.nnodes, L.xy, L.ntris, L.tris, 6, hex, (cs_harmonic_weights)w, out, &err), CS_OK);
        double amin = 1e300, bd = 0;
        for (int64_t t = 0; t < L.ntris; ++t) amin = fmin(amin, tri_signed_area(out, L.tris + 3 * t));
        for (int64_t j = 0; j < nb; ++j) {
            double d = 1e300;
            for (int e = 0; e < 6; ++e) d = fmin(d, point_segment_distance(out + 2 * loop[j], hex + 2 * e, hex + 2 * ((e + 1) % 6)));
            bd = fmax(bd, d);
        }
        printf("    %s weights onto a hexagon: min triangle area %.4e (> 0), boundary off polygon %.1e\n",
               w ? "mean value" : "cotangent", amin, bd);
        assert_true(amin > 0);
        assert_true(bd < 1e-12);
    }
    /* offsets through a mesh map: onto a rotated, scaled copy of its own square (the harmonic
     * map is then that similarity) every offset scales by the same factor */
    {
        cs_layout S;
        assert_int_equal(cs_layout_copy(&L, &S, &err), CS_OK);
        cs_test_rng rng = {3};
        for (int64_t s = 0; s < cs_layout_nsegments(&S); ++s) S.offsets[s] = cs_test_uniform(&rng, -0.03, 0.03);
        double *old = cs_malloc(sizeof(double) * (size_t)cs_layout_nsegments(&S));
        memcpy(old, S.offsets, sizeof(double) * (size_t)cs_layout_nsegments(&S));
        const double sc = 1.7, th = 0.4;
        double sim[8];
        for (int i = 0; i < 4; ++i)
            sim[2 * i] = sc * (cos(th) * sq[2 * i] - sin(th) * sq[2 * i + 1]),
            sim[2 * i + 1] = sc * (sin(th) * sq[2 * i] + cos(th) * sq[2 * i + 1]); /* poly[0] = (0, 0): the corner node starts */
        cs_layout_edit es = {0};
        es.kind = CS_EDIT_HARMONIC, es.npoly = 4, es.poly = sim, es.weights = CS_HARMONIC_COTAN;
        assert_int_equal(cs_layout_apply_edits(&S, 1, &es, &err), CS_OK);
        double oe = 0, om = 0;
        for (int64_t s = 0; s < cs_layout_nsegments(&S); ++s) oe = fmax(oe, fabs(S.offsets[s] - sc * old[s])), om = fmax(om, fabs(sc * old[s]));
        printf("    offsets through the harmonic similarity: max |c⊥ - 1.7 c⊥_old| %.2e (tol 1e-3 of %.3f)\n", oe, om);
        assert_true(oe < 1e-3 * om);
        cs_free(old);
        cs_layout_free(&S);
    }
    cs_layout_edit ed = {0};
    ed.kind = CS_EDIT_HARMONIC, ed.npoly = 6, ed.poly = hex, ed.weights = CS_HARMONIC_MEAN_VALUE;
    assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
    check_linkage(&L, "harmonic hexagon");
    /* rhombic cells: boundary half-cells are single triangles; still injective */
    cs_layout R;
    ld.rhombic = true, ld.nx = 11, ld.ny = 9;
    assert_int_equal(cs_layout_lattice(&ld, &R, &err), CS_OK);
    double *ro = cs_malloc(sizeof(double) * 2 * (size_t)R.nnodes);
    for (int w = 0; w < 2; ++w) {
        assert_int_equal(cs_harmonic_map(R.nnodes, R.xy, R.ntris, R.tris, 6, hex, (cs_harmonic_weights)w, ro, &err), CS_OK);
        double amin = 1e300;
        for (int64_t t = 0; t < R.ntris; ++t) amin = fmin(amin, tri_signed_area(ro, R.tris + 3 * t));
        printf("    rhombic 11x9, %s weights onto the hexagon: min triangle area %.4e (> 0)\n", w ? "mean value" : "cotangent", amin);
        assert_true(amin > 0);
    }
    cs_free(ro);
    cs_layout_free(&R);
    double cw[8] = {0, 0, 0, 2, 2, 2, 2, 0};
    assert_int_equal(cs_harmonic_map(L.nnodes, L.xy, L.ntris, L.tris, 4, cw, CS_HARMONIC_COTAN, out, &err), CS_ERR_INVALID);
    cs_free(out);
    cs_layout_free(&L);
}

/* ---------------------------------------------------------------------------------- */

/* max over triangles and corners of |angle(out) - angle(in)| and its mean */
static void angle_distortion(const cs_layout *L, const double *ref, const double *out, double *mx, double *mean)
{
    *mx = 0, *mean = 0;
    for (int64_t t = 0; t < L->ntris; ++t)
        for (int e = 0; e < 3; ++e) {
            double an[2];
            for (int w = 0; w < 2; ++w) {
                const double *xy = w ? out : ref;
                const double *o = xy + 2 * L->tris[3 * t + e], *a = xy + 2 * L->tris[3 * t + (e + 1) % 3],
                             *b = xy + 2 * L->tris[3 * t + (e + 2) % 3];
                double u[2] = {a[0] - o[0], a[1] - o[1]}, v[2] = {b[0] - o[0], b[1] - o[1]};
                an[w] = atan2(u[0] * v[1] - u[1] * v[0], u[0] * v[0] + u[1] * v[1]);
            }
            double d = fabs(an[1] - an[0]);
            *mx = fmax(*mx, d), *mean += d / (3.0 * (double)L->ntris);
        }
}

/* least-squares rigid alignment of a onto b (n points): max residual */
static double rigid_residual(int64_t n, const double *a, const double *b)
{
    double ca[2] = {0, 0}, cb[2] = {0, 0};
    for (int64_t i = 0; i < n; ++i)
        for (int c = 0; c < 2; ++c) ca[c] += a[2 * i + c] / (double)n, cb[c] += b[2 * i + c] / (double)n;
    double sxx = 0, sxy = 0;
    for (int64_t i = 0; i < n; ++i) {
        double ax = a[2 * i] - ca[0], ay = a[2 * i + 1] - ca[1], bx = b[2 * i] - cb[0], by = b[2 * i + 1] - cb[1];
        sxx += ax * bx + ay * by, sxy += ax * by - ay * bx;
    }
    double th = atan2(sxy, sxx), c = cos(th), s = sin(th), res = 0;
    for (int64_t i = 0; i < n; ++i) {
        double ax = a[2 * i] - ca[0], ay = a[2 * i + 1] - ca[1];
        res = fmax(res, hypot(c * ax - s * ay - (b[2 * i] - cb[0]), s * ax + c * ay - (b[2 * i + 1] - cb[1])));
    }
    return res;
}

static void design_family_bff(void **state)
{
    (void)state;
    cs_error err;
    cs_mobius_def md = cs_mobius_def_default();
    md.height = 0.3, md.radius = 1.0, md.rot_x = 0.3, md.rot_y = 0.2;
    double res[2], dist[2];
    for (int lev = 0; lev < 2; ++lev) {
        cs_lattice_def ld = cs_lattice_def_default();
        ld.nx = ld.ny = lev ? 25 : 13, ld.dx = ld.dy = 1.0 / (double)(ld.nx - 1), ld.origin[0] = ld.origin[1] = -0.5;
        ld.rhombic = false;
        cs_layout L;
        assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
        int64_t n = L.nnodes;
        double *out = cs_malloc(sizeof(double) * 2 * (size_t)n), *ex = cs_malloc(sizeof(double) * 2 * (size_t)n);
        double *u = cs_calloc((size_t)n, sizeof(double));
        if (lev == 0) { /* u_B = 0: the identity */
            assert_int_equal(cs_bff_map(n, L.xy, L.ntris, L.tris, CS_BFF_SCALE, NULL, out, &err), CS_OK);
            double id = 0;
            for (int64_t i = 0; i < 2 * n; ++i) id = fmax(id, fabs(out[i] - L.xy[i]));
            printf("    BFF u_B = 0: |f(x) - x| %.2e (tol 1e-12)\n", id);
            assert_true(id < 1e-12);
        }
        /* exact Möbius map: u = log |f'| (from the central-difference Jacobian) */
        assert_int_equal(cs_mobius_map(&md, n, L.xy, ex, &err), CS_OK);
        for (int64_t v = 0; v < n; ++v) {
            const double h = 1e-6;
            double p[4] = {L.xy[2 * v] + h, L.xy[2 * v + 1], L.xy[2 * v] - h, L.xy[2 * v + 1]}, o[4];
            assert_int_equal(cs_mobius_map(&md, 2, p, o, &err), CS_OK);
            u[v] = log(hypot(o[0] - o[2], o[1] - o[3]) / (2 * h));
        }
        assert_int_equal(cs_bff_map(n, L.xy, L.ntris, L.tris, CS_BFF_SCALE, u, out, &err), CS_OK);
        double diam = 0;
        for (int64_t v = 0; v < n; ++v) diam = fmax(diam, hypot(ex[2 * v] - ex[0], ex[2 * v + 1] - ex[1]));
        res[lev] = rigid_residual(n, out, ex) / diam;
        double amx, amean;
        angle_distortion(&L, ex, out, &amx, &amean); /* against the exact Möbius image */
        dist[lev] = amean;
        printf("    BFF with Möbius scale, %lldx%lld: max dev. from exact / diameter %.3e, triangle angles vs the exact image max %.2e mean %.2e\n",
               (long long)ld.nx, (long long)ld.ny, res[lev], amx, amean);
        if (lev == 1) {
            /* target curvature: a disk (boundary nodes on a circle up to discretization) */
            assert_int_equal(cs_bff_map(n, L.xy, L.ntris, L.tris, CS_BFF_CURVATURE, NULL, out, &err), CS_OK);
            int64_t loop[256], nb = cs_mesh_boundary_loop(n, L.ntris, L.tris, loop);
            double c[2] = {0, 0}, rmin = 1e300, rmax = 0, amin = 1e300;
            for (int64_t j = 0; j < nb; ++j) c[0] += out[2 * loop[j]] / (double)nb, c[1] += out[2 * loop[j] + 1] / (double)nb;
            for (int64_t j = 0; j < nb; ++j) {
                double r = hypot(out[2 * loop[j]] - c[0], out[2 * loop[j] + 1] - c[1]);
                rmin = fmin(rmin, r), rmax = fmax(rmax, r);
            }
            for (int64_t t = 0; t < L.ntris; ++t) amin = fmin(amin, tri_signed_area(out, L.tris + 3 * t));
            angle_distortion(&L, L.xy, out, &amx, &amean);
            printf("    BFF onto a disk: radius spread %.3e (rel., tol 2e-4), min area %.2e, angle distortion mean %.3f\n",
                   (rmax - rmin) / rmax, amin, amean);
            assert_true((rmax - rmin) / rmax < 2e-4);
            assert_true(amin > 0);
            double *bad = cs_calloc((size_t)n, sizeof(double)); /* curvature summing to 0, not 2π */
            assert_int_equal(cs_bff_map(n, L.xy, L.ntris, L.tris, CS_BFF_CURVATURE, bad, out, &err), CS_ERR_INVALID);
            cs_free(bad);
            cs_layout_edit ed = {0};
            ed.kind = CS_EDIT_BFF, ed.bff_target = CS_BFF_SCALE, ed.bff_value = u;
            assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
            check_linkage(&L, "BFF Möbius 25x25");
        }
        cs_free(out), cs_free(ex), cs_free(u);
        cs_layout_free(&L);
    }
    printf("    refinement: deviation ratio %.2f, mean angle distortion ratio %.2f\n", res[0] / res[1], dist[0] / dist[1]);
    assert_true(res[1] < 2e-3 && res[0] / res[1] > 1.8);
    assert_true(dist[1] < 5e-3 && dist[0] / dist[1] > 1.5);
}

/* ---------------------------------------------------------------------------------- */

static void design_family_rbf(void **state)
{
    (void)state;
    cs_rbf_point p[2] = {{{0, 0}, 0.3, 1.5}, {{4, 0}, -0.2, 1.0}};
    double in[6] = {1.0, 0.0, 0.0, 0.0, 4.0, 0.5}, out[6];
    cs_rbf_map(2, p, 3, in, out);
    /* (1, 0): +0.3 e^{-1/2.25} from point 0, -0.2 e^{-9} × (-1) from point 1 */
    double ex0 = 1.0 + 0.3 * exp(-1.0 / 2.25) + 0.2 * exp(-9.0);
    double ex2y = 0.5 - 0.2 * exp(-0.25); /* (4, 0.5) pulled towards (4, 0) */
    double ex2x = 4.0 + 0.3 * exp(-16.25 / 2.25) * 4.0 / hypot(4.0, 0.5);
    double ex2yy = ex2y + 0.3 * exp(-16.25 / 2.25) * 0.5 / hypot(4.0, 0.5);
    double e = fmax(fabs(out[0] - ex0), fmax(fabs(out[1]), fmax(fabs(out[4] - ex2x), fabs(out[5] - ex2yy))));
    /* (0, 0) is centre 0 (own term skipped) and feels point 1: +0.2 e^{-16} along x */
    double e0 = fmax(fabs(out[2] - 0.2 * exp(-16.0)), fabs(out[3]));
    printf("    RBF vs closed form: %.2e (tol 1e-15); at a centre: %.2e (tol 1e-20)\n", e, e0);
    assert_true(e0 < 1e-20);
    assert_true(e < 1e-15);
    cs_error err;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = ld.ny = 7, ld.dx = ld.dy = 0.5;
    cs_layout L;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    cs_rbf_point q[2] = {{{1.5, 1.5}, 0.2, 0.8}, {{0.4, 2.6}, -0.15, 0.6}};
    double *before = cs_malloc(sizeof(double) * 2 * (size_t)L.nnodes);
    memcpy(before, L.xy, sizeof(double) * 2 * (size_t)L.nnodes);
    cs_layout_edit ed = {0};
    ed.kind = CS_EDIT_RBF, ed.nrbf = 2, ed.rbf = q;
    assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
    int64_t v = 2 * 7 + 3; /* (1.5, 1.0): pushed away from (1.5, 1.5) along -y */
    double dy = L.xy[2 * v + 1] - before[2 * v + 1];
    printf("    node (1.5, 1.0) moved by %.6f in y (repelled; expected about %.6f)\n", dy, -0.2 * exp(-0.25 / 0.64));
    assert_true(dy < 0 && fabs(dy + 0.2 * exp(-0.25 / 0.64)) < 1e-3);
    double offmax = 0;
    for (int64_t s = 0; s < cs_layout_nsegments(&L); ++s) offmax = fmax(offmax, fabs(L.offsets[s]));
    printf("    remapped offsets: max |c⊥| %.4f m (curved segments)\n", offmax);
    assert_true(offmax > 1e-3);
    check_linkage(&L, "RBF lattice 7x7");
    cs_free(before);
    cs_layout_free(&L);
    /* an attracting point strong enough to pull nodes past its centre folds the lattice: refused,
     * naming the cell; a weaker one passes */
    cs_rbf_point fold = {{1.5, 1.5}, -1.5, 0.6};
    ed.nrbf = 1, ed.rbf = &fold;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_ERR_INVALID);
    printf("    folding RBF: %s\n", err.message);
    assert_non_null(strstr(err.message, "folds the layout"));
    cs_layout_free(&L);
    fold.strength = -0.1;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
    cs_layout_free(&L);
}

static void design_family_topology(void **state)
{
    (void)state;
    cs_error err;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = ld.ny = 5;
    cs_layout L;
    /* a far column: its row segments are long, dropped; the column is then pruned */
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    for (int64_t j = 0; j < 5; ++j) L.xy[2 * (j * 5 + 4)] = 10;
    cs_layout_edit ed = {0};
    ed.kind = CS_EDIT_DROP_LONG, ed.max_length = 2.0;
    assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
    printf("    drop long + prune: nodes %lld curves %lld segments %lld (expect 20, 9, 31)\n", (long long)L.nnodes,
           (long long)L.ncurves, (long long)cs_layout_nsegments(&L));
    assert_int_equal(L.nnodes, 20);
    assert_int_equal(L.ncurves, 9);
    assert_int_equal(cs_layout_nsegments(&L), 31);
    check_linkage(&L, "after drop long");
    cs_layout_free(&L);
    /* remove the centre: rows and columns split */
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    int64_t centre = 12;
    assert_int_equal(cs_layout_remove_nodes(&L, 1, &centre, &err), CS_OK);
    assert_int_equal(L.nnodes, 24);
    assert_int_equal(L.ncurves, 12);
    assert_int_equal(cs_layout_nsegments(&L), 36);
    check_linkage(&L, "centre removed");
    cs_layout_free(&L);
    /* remove (2,1), (2,3): column 2 vanishes, nodes (2,0), (2,2), (2,4) merged into their rows */
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    for (int64_t s = 0; s < cs_layout_nsegments(&L); ++s) L.offsets[s] = 0.05; /* curved segments */
    int64_t rm[2] = {7, 17};
    ed.kind = CS_EDIT_REMOVE_NODES, ed.nremove = 2, ed.remove = rm;
    assert_int_equal(cs_layout_apply_edits(&L, 1, &ed, &err), CS_OK);
    printf("    remove 2 + merge: nodes %lld curves %lld segments %lld (expect 20, 11, 29)\n", (long long)L.nnodes,
           (long long)L.ncurves, (long long)cs_layout_nsegments(&L));
    assert_int_equal(L.nnodes, 20);
    assert_int_equal(L.ncurves, 11);
    assert_int_equal(cs_layout_nsegments(&L), 29);
    double mo = 0; /* merged row segment (1,0)-(3,0) of length 2: its control point lies on the old curve */
    for (int64_t s = 0; s < cs_layout_nsegments(&L); ++s) mo = fmax(mo, L.offsets[s]);
    printf("    merged segment offset %.4f (old chord midpoints at 0.05)\n", mo);
    assert_true(mo > 0.04 && mo < 0.06);
    check_linkage(&L, "merged");
    cs_layout_free(&L);
    /* removing everything is an error */
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    int64_t all[25];
    for (int i = 0; i < 25; ++i) all[i] = i;
    assert_int_equal(cs_layout_remove_nodes(&L, 25, all, &err), CS_ERR_INVALID);
    cs_layout_free(&L);
}

/* Opening angles against the linkage's own (rest) opening angles, histogram counts. */
static void design_family_opening_angles(void **state)
{
    (void)state;
    cs_error err;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = ld.ny = 7, ld.dx = 0.3, ld.dy = 0.25, ld.rhombic = true;
    cs_layout L;
    assert_int_equal(cs_layout_lattice(&ld, &L, &err), CS_OK);
    cs_layout_edit ed[2] = {{0}, {0}};
    ed[0].kind = CS_EDIT_MOBIUS, ed[0].mobius = cs_mobius_def_default(), ed[0].mobius.rot_x = 0.5, ed[0].mobius.height = 0.5;
    cs_rbf_point rp = {{0.9, 0.7}, 0.1, 0.5};
    ed[1].kind = CS_EDIT_RBF, ed[1].nrbf = 1, ed[1].rbf = &rp;
    assert_int_equal(cs_layout_apply_edits(&L, 2, ed, &err), CS_OK);
    cs_angle_stats as;
    assert_int_equal(cs_layout_opening_angles(&L, NULL, 12, &as, &err), CS_OK);
    int64_t tot = 0;
    printf("    histogram:");
    for (int64_t b = 0; b < as.nbins; ++b) printf(" %lld", (long long)as.hist[b]), tot += as.hist[b];
    printf("\n    angles: min %.4f max %.4f range %.4f mean %.4f\n", as.min, as.max, as.range, as.mean);
    assert_int_equal(tot, as.njoints);
    assert_true(as.range > 0.01);
    /* linkage opening angles (from the rest joint edges, N edges per segment), compared mod the
     * orientation (α or π - α): they approach the spline tangents' as the edges shrink */
    double worst[2];
    const int64_t Ns[2] = {10, 40};
    for (int lev = 0; lev < 2; ++lev) {
        cs_design_def dd = cs_layout_design_def(&L, NULL);
        dd.edges_per_segment = Ns[lev];
        cs_design *d = cs_design_create(&dd, &err);
        assert_non_null(d);
        double *q = cs_malloc(sizeof(double) * (size_t)cs_design_nvars(d));
        cs_layout_q(&L, q);
        cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
        cs_design_linkage dl;
        assert_int_equal(cs_design_to_linkage_def(d, q, &pr, &dl, &err), CS_OK);
        cs_linkage *lk = cs_linkage_create(&dl.def, &err);
        assert_non_null(lk);
        assert_int_equal(cs_linkage_njoints(lk), as.njoints);
        double *al = cs_malloc(sizeof(double) * (size_t)cs_linkage_njoints(lk));
        cs_linkage_opening_angles(lk, cs_linkage_state(lk), al);
        worst[lev] = 0;
        for (int64_t j = 0; j < as.njoints; ++j)
            worst[lev] = fmax(worst[lev], fmin(fabs(al[j] - as.angles[j]), fabs(al[j] - (CS_PI - as.angles[j]))));
        cs_free(al), cs_free(q);
        cs_linkage_destroy(&lk);
        cs_design_linkage_free(&dl);
        cs_design_destroy(&d);
    }
    printf("    vs linkage rest opening angles: max diff N = 10: %.2e, N = 40: %.2e rad (ratio %.2f, O(edge))\n", worst[0],
           worst[1], worst[0] / worst[1]);
    assert_true(worst[0] < 5e-2 && worst[1] < 1.5e-2 && worst[0] / worst[1] > 2.5);
    cs_angle_stats_free(&as);
    cs_layout_free(&L);
}

int test_design_family_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_family_lattices),        cmocka_unit_test(design_family_annulus),
        cmocka_unit_test(design_family_ring),            cmocka_unit_test(design_family_mobius_conformal),
        cmocka_unit_test(design_family_harmonic),        cmocka_unit_test(design_family_bff),
        cmocka_unit_test(design_family_rbf),             cmocka_unit_test(design_family_topology),
        cmocka_unit_test(design_family_opening_angles),  cmocka_unit_test(design_family_size_bound),
    };
    return cmocka_run_group_tests_name("design_family", tests, NULL, NULL);
}
