/* Polar-rectangle edits of the annulus (periodic seam, reduction to the plain annulus,
 * independent inner/outer ring edits, folds rejected) and composition of layouts by cutting and
 * reconnecting boundary curves (two lattices side by side = one lattice, rhombic lattices,
 * a lattice with a half annulus, infeasible compositions rejected). Every result goes through
 * cs_design_create → cs_design_to_linkage_def → cs_linkage_create with zero flat energy. */
#include "test_util.h"
#include "layout_check.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/design_family.h"
#include "cshell/linkage.h"

static int64_t count_joints(const cs_layout *L, int64_t *free_ends)
{
    int64_t *cnt = cs_calloc((size_t)L->nnodes, sizeof(int64_t)), j = 0, f = 0;
    for (int64_t i = 0; i < L->curve_start[L->ncurves]; ++i) ++cnt[L->curve_nodes[i]];
    for (int64_t v = 0; v < L->nnodes; ++v) j += cnt[v] == 2, f += cnt[v] == 1;
    cs_free(cnt);
    if (free_ends) *free_ends = f;
    return j;
}

/* the design, linkage and flat energy of L; returns the linkage joint count */
static int64_t check_linkage(const cs_layout *L, const char *label)
{
    int64_t nj = cs_test_flat_linkage(L, label), fe = 0;
    printf("    %-30s free ends %3lld\n", "", (long long)(count_joints(L, &fe), fe));
    assert_int_equal(nj, count_joints(L, NULL));
    return nj;
}

static double max_abs_diff(const double *a, const double *b, int64_t n)
{
    double m = 0;
    for (int64_t i = 0; i < n; ++i) m = fmax(m, fabs(a[i] - b[i]));
    return m;
}

/* ---------------------------------------------------------------------------------- */

static void design_compose_polar_identity(void **state)
{
    (void)state;
    cs_error err;
    cs_annulus_def ad = cs_annulus_def_default();
    ad.control_points = 2;
    for (int variant = 0; variant < 3; ++variant) {
        if (variant == 1) ad.seam_stub = 0;
        if (variant == 2) ad.rhombic = true, ad.nangular = 16, ad.nrings = 5;
        cs_layout P, Q;
        assert_int_equal(cs_layout_annulus(&ad, &P, &err), CS_OK);
        assert_int_equal(cs_layout_annulus_polar(&ad, 0, NULL, &Q, &err), CS_OK);
        assert_int_equal(P.nnodes, Q.nnodes);
        assert_int_equal(P.ncurves, Q.ncurves);
        assert_memory_equal(P.curve_start, Q.curve_start, sizeof(int64_t) * (size_t)(P.ncurves + 1));
        assert_memory_equal(P.curve_nodes, Q.curve_nodes, sizeof(int64_t) * (size_t)P.curve_start[P.ncurves]);
        double dx = max_abs_diff(P.xy, Q.xy, 2 * P.nnodes);
        double doff = max_abs_diff(P.offsets, Q.offsets, P.control_points * cs_layout_nsegments(&P));
        printf("    no polar edits vs plain annulus (variant %d): nodes %.2e m, offsets %.2e m\n", variant, dx, doff);
        assert_true(dx < 1e-12 && doff < 1e-12);
        cs_layout_free(&P), cs_layout_free(&Q);
    }
}

static void design_compose_polar_seam(void **state)
{
    (void)state;
    cs_error err;
    cs_polar_edit E[3];
    memset(E, 0, sizeof E);
    /* a point attracting the outer rings across the seam (centre beyond the outer side: the
     * RBF's singular centre stays off the rectangle) */
    E[0].kind = CS_POLAR_RBF, E[0].theta = 0.15, E[0].rho = 1.3, E[0].strength = -0.1, E[0].extent = 0.8;
    E[1].kind = CS_POLAR_TWIST, E[1].tau = 0.4;
    E[2].kind = CS_POLAR_PROFILE, E[2].power = 1.5;
    /* the map commutes with θ ↦ θ + 2π */
    double worst = 0;
    for (int i = 0; i <= 20; ++i) {
        double rho = i / 20.0, in[4] = {0.0, rho, 2 * CS_PI, rho}, o[4];
        cs_polar_map(3, E, 2, in, o);
        worst = fmax(worst, fmax(fabs(o[2] - o[0] - 2 * CS_PI), fabs(o[3] - o[1])));
        double in2[4] = {0.1, rho, 0.1 - 4 * CS_PI, rho}, o2[4];
        cs_polar_map(3, E, 2, in2, o2);
        worst = fmax(worst, fmax(fabs(o2[0] - o2[2] - 4 * CS_PI), fabs(o2[3] - o2[1])));
    }
    printf("    polar map at theta and theta + 2 pi k: max mismatch %.2e\n", worst);
    assert_true(worst < 1e-12);
    /* the seam stubs lie on the image of the closed ring: stub at -s dθ ≡ 2π - s dθ */
    cs_annulus_def ad = cs_annulus_def_default();
    ad.control_points = 3;
    cs_layout L;
    assert_int_equal(cs_layout_annulus_polar(&ad, 3, E, &L, &err), CS_OK);
    const int64_t M = ad.nangular, R = ad.nrings;
    const double dth = 2 * CS_PI / (double)M;
    double seam = 0, moved = 0;
    for (int64_t i = 0; i < R; ++i) {
        double rho = (double)i / (double)(R - 1), pts[4] = {2 * CS_PI - ad.seam_stub * dth, rho,
                                                             2 * CS_PI - (1 - ad.seam_stub) * dth, rho};
        cs_polar_map(3, E, 2, pts, pts);
        for (int s = 0; s < 2; ++s) {
            double r = ad.r_inner + (ad.r_outer - ad.r_inner) * pts[2 * s + 1];
            const double *x = L.xy + 2 * (M * R + 2 * i + s);
            seam = fmax(seam, hypot(x[0] - r * cos(pts[2 * s]), x[1] - r * sin(pts[2 * s])));
        }
        /* the joint at θ = 0 on the ring moved by the edits */
        const double *x0 = L.xy + 2 * (i * M);
        moved = fmax(moved, fabs(x0[1]));
    }
    printf("    seam stubs vs the closed ring's image past 2 pi: %.2e m; seam joints moved off y = 0 by up to %.3f m\n", seam,
           moved);
    assert_true(seam < 1e-12);
    assert_true(moved > 0.05);
    check_linkage(&L, "polar annulus rbf+twist+profile");
    cs_layout_free(&L);
    ad.rhombic = true, ad.nangular = 16, ad.nrings = 5;
    assert_int_equal(cs_layout_annulus_polar(&ad, 3, E, &L, &err), CS_OK);
    check_linkage(&L, "polar rhombic annulus");
    cs_layout_free(&L);
}

static void design_compose_polar_rings(void **state)
{
    (void)state;
    cs_error err;
    cs_annulus_def ad = cs_annulus_def_default();
    ad.nangular = 24, ad.nrings = 5;
    cs_layout P, L;
    assert_int_equal(cs_layout_annulus(&ad, &P, &err), CS_OK);
    /* a repelling point on the inner ring at θ = π: the inner ring moves, the outer one barely */
    cs_polar_edit e;
    memset(&e, 0, sizeof e);
    e.kind = CS_POLAR_RBF, e.theta = CS_PI, e.rho = -0.05, e.strength = 0.1, e.extent = 0.3;
    assert_int_equal(cs_layout_annulus_polar(&ad, 1, &e, &L, &err), CS_OK);
    double inner = 0, outer = 0;
    for (int64_t m = 0; m < ad.nangular; ++m) {
        inner = fmax(inner, hypot(L.xy[2 * m] - P.xy[2 * m], L.xy[2 * m + 1] - P.xy[2 * m + 1]));
        int64_t v = (ad.nrings - 1) * ad.nangular + m;
        outer = fmax(outer, hypot(L.xy[2 * v] - P.xy[2 * v], L.xy[2 * v + 1] - P.xy[2 * v + 1]));
    }
    printf("    inner-ring RBF: inner ring moved %.3e m, outer ring %.3e m\n", inner, outer);
    assert_true(inner > 0.05 && outer < 1e-5);
    check_linkage(&L, "polar annulus, inner RBF");
    cs_layout_free(&L);
    /* the profile: ring radii r_inner + (r_outer - r_inner) (i/(R-1))^p */
    e.kind = CS_POLAR_PROFILE, e.power = 2;
    assert_int_equal(cs_layout_annulus_polar(&ad, 1, &e, &L, &err), CS_OK);
    double dev = 0;
    for (int64_t i = 0; i < ad.nrings; ++i) {
        double rho = (double)i / (double)(ad.nrings - 1), r = 1 + rho * rho;
        for (int64_t m = 0; m < ad.nangular; ++m)
            dev = fmax(dev, fabs(hypot(L.xy[2 * (i * ad.nangular + m)], L.xy[2 * (i * ad.nangular + m) + 1]) - r));
    }
    printf("    profile p = 2: ring radii off r(rho) by %.2e m\n", dev);
    assert_true(dev < 1e-12);
    check_linkage(&L, "polar annulus, profile p=2");
    cs_layout_free(&L);
    /* the twist: radial curves become spirals; the outer joint at θ = τ */
    e.kind = CS_POLAR_TWIST, e.tau = 0.5;
    assert_int_equal(cs_layout_annulus_polar(&ad, 1, &e, &L, &err), CS_OK);
    const double *xo = L.xy + 2 * ((ad.nrings - 1) * ad.nangular);
    printf("    twist 0.5: outer joint of the first radial curve at theta %.15f\n", atan2(xo[1], xo[0]));
    assert_true(fabs(atan2(xo[1], xo[0]) - 0.5) < 1e-12);
    double maxoff = 0;
    for (int64_t s = 0; s < cs_layout_nsegments(&L); ++s) maxoff = fmax(maxoff, fabs(L.offsets[s]));
    assert_true(maxoff > 1e-3); /* the spirals bend */
    check_linkage(&L, "polar annulus, twist");
    cs_layout_free(&L);
    /* errors */
    e.kind = CS_POLAR_PROFILE, e.power = 0;
    assert_int_equal(cs_layout_annulus_polar(&ad, 1, &e, &L, &err), CS_ERR_INVALID);
    printf("    power 0: %s\n", err.message);
    e.kind = CS_POLAR_RBF, e.theta = 1, e.rho = 0.5, e.strength = 2.0, e.extent = 0.3; /* tears/folds */
    assert_int_equal(cs_layout_annulus_polar(&ad, 1, &e, &L, &err), CS_ERR_INVALID);
    printf("    strong RBF: %s\n", err.message);
    assert_non_null(strstr(err.message, "fold"));
    e.extent = 0;
    assert_int_equal(cs_layout_annulus_polar(&ad, 1, &e, &L, &err), CS_ERR_INVALID);
    cs_layout_free(&P);
}

/* ---------------------------------------------------------------------------------- */

/* every node of X at a node of Y (within tol) and the same counts */
static double node_set_distance(const cs_layout *X, const cs_layout *Y)
{
    double worst = 0;
    for (int64_t v = 0; v < X->nnodes; ++v) {
        double best = INFINITY;
        for (int64_t u = 0; u < Y->nnodes; ++u)
            best = fmin(best, hypot(X->xy[2 * v] - Y->xy[2 * u], X->xy[2 * v + 1] - Y->xy[2 * u + 1]));
        worst = fmax(worst, best);
    }
    return worst;
}

static void design_compose_lattices(void **state)
{
    (void)state;
    cs_error err;
    cs_lattice_def la = cs_lattice_def_default(), lb = la;
    la.nx = 5, la.ny = 4, lb.nx = 4, lb.ny = 4, lb.origin[0] = 4;
    cs_layout A, B, C, D;
    assert_int_equal(cs_layout_lattice(&la, &A, &err), CS_OK);
    assert_int_equal(cs_layout_lattice(&lb, &B, &err), CS_OK);
    cs_compose_def cd = cs_compose_def_default();
    cd.point[0] = 4;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_OK);
    cs_lattice_def ld = la;
    ld.nx = 8;
    assert_int_equal(cs_layout_lattice(&ld, &D, &err), CS_OK);
    printf("    5x4 + 4x4 lattices along x = 4: %lld nodes, %lld curves, %lld segments (8x4 lattice: %lld, %lld, %lld)\n",
           (long long)C.nnodes, (long long)C.ncurves, (long long)cs_layout_nsegments(&C), (long long)D.nnodes,
           (long long)D.ncurves, (long long)cs_layout_nsegments(&D));
    assert_int_equal(C.nnodes, 32);
    assert_int_equal(C.ncurves, 12);
    assert_int_equal(cs_layout_nsegments(&C), 4 * 7 + 8 * 3);
    int64_t nrows = 0;
    for (int64_t c = 0; c < C.ncurves; ++c)
        if (C.family[c] == 0) assert_int_equal(C.curves[c].nnodes, 8), ++nrows;
    assert_int_equal(nrows, 4);
    assert_true(node_set_distance(&C, &D) < 1e-12 && node_set_distance(&D, &C) < 1e-12);
    assert_int_equal(check_linkage(&C, "lattice + lattice"), 32);
    cs_layout_free(&C);

    /* a cut through A (A keeps x <= 2.5, B kept from x = 4): no shared node → rejected */
    cd.point[0] = 2.5;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_ERR_INVALID);
    printf("    cut at x = 2.5: %s\n", err.message);
    assert_non_null(strstr(err.message, "share no node"));
    /* B taller, shifted down by one row: joins where the rows meet, B's column kept above/below */
    cs_layout_free(&B);
    lb.ny = 6, lb.origin[1] = -1;
    assert_int_equal(cs_layout_lattice(&lb, &B, &err), CS_OK);
    cd.point[0] = 4;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_OK);
    /* nodes 20 (A) + 24 (B) - 4 merged; curves: rows 4 joined + 2 of B, columns 5 of A (the one on the
     * cut extended by B's column above and below) + 3 of B */
    assert_int_equal(C.nnodes, 40);
    assert_int_equal(C.ncurves, 6 + 8);
    int64_t longest = 0;
    for (int64_t c = 0; c < C.ncurves; ++c)
        if (C.family[c] == 1) longest = C.curves[c].nnodes > longest ? C.curves[c].nnodes : longest;
    assert_int_equal(longest, 6);
    check_linkage(&C, "lattice + taller lattice");
    cs_layout_free(&C);
    /* spacing that does not match along the cut: rejected */
    cs_layout_free(&B);
    lb.ny = 7, lb.dy = 0.5, lb.origin[1] = 0;
    assert_int_equal(cs_layout_lattice(&lb, &B, &err), CS_OK);
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_ERR_INVALID);
    printf("    dy 1 vs 0.5: %s\n", err.message);
    assert_non_null(strstr(err.message, "do not match"));
    /* a rotated lattice touching the cut at a point of no A node, and different k */
    cs_layout_free(&B);
    lb = la, lb.nx = 3, lb.origin[0] = 3.5, lb.origin[1] = 0.5, lb.rotation = 0.2;
    assert_int_equal(cs_layout_lattice(&lb, &B, &err), CS_OK);
    cd.point[0] = 3.5;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_ERR_INVALID);
    printf("    unrelated lattices: %s\n", err.message);
    cs_layout_free(&B);
    lb = la, lb.origin[0] = 4, lb.control_points = 2;
    assert_int_equal(cs_layout_lattice(&lb, &B, &err), CS_OK);
    cd.point[0] = 4;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "control points"));
    cs_layout_free(&A), cs_layout_free(&B), cs_layout_free(&D);
}

static void design_compose_rhombic(void **state)
{
    (void)state;
    cs_error err;
    /* rhombic lattices: the diagonals of A ending at x = 6 continue into B (same parity) */
    cs_lattice_def la = cs_lattice_def_default(), lb;
    la.nx = 7, la.ny = 5, la.rhombic = true, la.dy = 0.8;
    lb = la, lb.nx = 5, lb.origin[0] = 6;
    cs_layout A, B, C, D;
    assert_int_equal(cs_layout_lattice(&la, &A, &err), CS_OK);
    assert_int_equal(cs_layout_lattice(&lb, &B, &err), CS_OK);
    cs_compose_def cd = cs_compose_def_default();
    cd.point[0] = 6;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_OK);
    cs_lattice_def ld = la;
    ld.nx = 11;
    assert_int_equal(cs_layout_lattice(&ld, &D, &err), CS_OK);
    printf("    rhombic 7x5 + 5x5: %lld nodes, %lld curves, %lld segments (11x5: %lld, %lld, %lld)\n", (long long)C.nnodes,
           (long long)C.ncurves, (long long)cs_layout_nsegments(&C), (long long)D.nnodes, (long long)D.ncurves,
           (long long)cs_layout_nsegments(&D));
    assert_int_equal(C.nnodes, D.nnodes);
    assert_int_equal(C.ncurves, D.ncurves);
    assert_int_equal(cs_layout_nsegments(&C), cs_layout_nsegments(&D));
    assert_true(node_set_distance(&C, &D) < 1e-12);
    assert_int_equal(check_linkage(&C, "rhombic + rhombic"), check_linkage(&D, "rhombic 11x5"));
    cs_layout_free(&C), cs_layout_free(&D);
    /* reconnection off: four curve ends at each seam node → rejected */
    cd.join = false;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_ERR_INVALID);
    printf("    rhombic, join off: %s\n", err.message);
    assert_non_null(strstr(err.message, "on 4 curves"));
    cs_layout_free(&A), cs_layout_free(&B);
}

static void design_compose_lattice_annulus(void **state)
{
    (void)state;
    cs_error err;
    /* left half of an annulus (r 1..2, 4 rings, 12 joints per ring: radial curves on x = 0 at
     * θ = π/2, 3π/2) and a lattice on the right, column x = 0, rows y = -2 + j/3 */
    cs_annulus_def ad = cs_annulus_def_default();
    ad.control_points = 2;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = 4, ld.ny = 13, ld.dx = 0.4, ld.dy = 1.0 / 3.0, ld.origin[0] = 0, ld.origin[1] = -2, ld.control_points = 2;
    cs_layout An, La, C;
    assert_int_equal(cs_layout_annulus(&ad, &An, &err), CS_OK);
    assert_int_equal(cs_layout_lattice(&ld, &La, &err), CS_OK);
    cs_compose_def cd = cs_compose_def_default();
    cd.direction[0] = 0, cd.direction[1] = -1; /* A (the lattice) keeps x >= 0, B (the annulus) x <= 0 */
    assert_int_equal(cs_layout_compose(&La, &An, &cd, &C, &err), CS_OK);
    /* nodes: lattice 52 + annulus half rings 4 × 7 - 8 merged on the cut; curves: lattice columns 4,
     * rows 13 - 8 + 4 (the rows at y = ±r_i continued through half ring i into one U-shaped curve
     * of 4 + 7 + 4 - 2 = 13 nodes), annulus radial curves θ = 2π/3 .. 4π/3 (5; those on x = 0
     * duplicate the lattice column) */
    printf("    lattice 4x13 + half annulus: %lld nodes, %lld curves, %lld segments\n", (long long)C.nnodes,
           (long long)C.ncurves, (long long)cs_layout_nsegments(&C));
    assert_int_equal(C.nnodes, 52 + 28 - 8);
    assert_int_equal(C.ncurves, 4 + 9 + 5);
    int64_t ucurves = 0;
    for (int64_t c = 0; c < C.ncurves; ++c)
        if (C.family[c] == 0 && C.curves[c].nnodes == 13) ++ucurves;
    assert_int_equal(ucurves, 4);
    assert_int_equal(check_linkage(&C, "lattice + half annulus"), 72);
    /* the arcs keep their offsets: the half ring curves stay on their circles */
    cs_layout_free(&C);
    /* 10 joints per ring: no annulus node on x = 0, nothing to reconnect: rejected */
    cs_layout_free(&An);
    ad.nangular = 10;
    assert_int_equal(cs_layout_annulus(&ad, &An, &err), CS_OK);
    assert_int_equal(cs_layout_compose(&La, &An, &cd, &C, &err), CS_ERR_INVALID);
    printf("    lattice + annulus with 10 joints per ring: %s\n", err.message);
    cs_layout_free(&An), cs_layout_free(&La);
}

/* a hand-made layout: curves given as node lists (family per curve), k = 1, offsets given */
static void hand_layout(cs_layout *L, int64_t nn, const double *xy, int64_t nc, const int64_t *start, const int64_t *nodes,
                        const int *fam, const double *off)
{
    memset(L, 0, sizeof *L);
    L->nnodes = nn, L->ncurves = nc, L->control_points = 1;
    L->xy = cs_malloc(sizeof(double) * 2 * (size_t)nn), memcpy(L->xy, xy, sizeof(double) * 2 * (size_t)nn);
    L->curve_start = cs_malloc(sizeof(int64_t) * (size_t)(nc + 1)), memcpy(L->curve_start, start, sizeof(int64_t) * (size_t)(nc + 1));
    L->curve_nodes = cs_malloc(sizeof(int64_t) * (size_t)start[nc]), memcpy(L->curve_nodes, nodes, sizeof(int64_t) * (size_t)start[nc]);
    L->family = cs_malloc(sizeof(int) * (size_t)nc), memcpy(L->family, fam, sizeof(int) * (size_t)nc);
    L->offsets = cs_malloc(sizeof(double) * (size_t)(start[nc] - nc)), memcpy(L->offsets, off, sizeof(double) * (size_t)(start[nc] - nc));
    L->tris = cs_malloc(sizeof(int64_t));
    L->curves = cs_calloc((size_t)nc, sizeof(cs_design_curve));
    for (int64_t c = 0; c < nc; ++c) L->curves[c].nnodes = start[c + 1] - start[c], L->curves[c].nodes = L->curve_nodes + start[c];
}

static void design_compose_through_node(void **state)
{
    (void)state;
    cs_error err;
    /* A: (0,0)-(1,0)-(2,0) crossed at (1,0); B: (2,0)-(3,0)-(4,0) crossed at (3,0). The joined
     * curve passes (2,0) with no crossing curve: that node is merged into one segment (1,0)-(3,0) */
    const double xa[10] = {0, 0, 1, 0, 2, 0, 1, -1, 1, 1}, xb[10] = {2, 0, 3, 0, 4, 0, 3, -1, 3, 1};
    const int64_t st[3] = {0, 3, 6}, nd[6] = {0, 1, 2, 3, 1, 4};
    const int fam[2] = {0, 1};
    const double oa[4] = {0, 0.1, 0, 0}, ob[4] = {0.1, 0, 0, 0}; /* bumps on both sides of the seam */
    cs_layout A, B, C;
    hand_layout(&A, 5, xa, 2, st, nd, fam, oa);
    hand_layout(&B, 5, xb, 2, st, nd, fam, ob);
    check_linkage(&A, "hand A");
    cs_compose_def cd = cs_compose_def_default();
    cd.point[0] = 2;
    assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_OK);
    assert_int_equal(C.nnodes, 8);
    assert_int_equal(C.ncurves, 3);
    assert_int_equal(C.curves[0].nnodes, 4);
    int64_t fe = 0;
    assert_int_equal(count_joints(&C, &fe), 2);
    assert_int_equal(fe, 6);
    /* the merged segment: control polygon (1,0) (1.5,0.1) (2,0) (2.5,0.1) (3,0) read at its middle */
    printf("    through node merged: segment (1,0)-(3,0) offset %.3f\n", C.offsets[1]);
    assert_true(fabs(C.offsets[1]) < 0.1 + 1e-12);
    check_linkage(&C, "joined through a free node");
    cs_layout_free(&C);
    cs_layout_free(&A);
    /* A with a crossing curve at (2,0): the seam node is a joint; B given in both orientations
     * (reversed: nodes backwards, offsets negated) gives the same joined curve and offsets */
    const double xa2[14] = {0, 0, 1, 0, 2, 0, 1, -1, 1, 1, 2, -1, 2, 1};
    const int64_t st2[4] = {0, 3, 6, 9}, nd2[9] = {0, 1, 2, 3, 1, 4, 5, 2, 6};
    const int fam2[3] = {0, 1, 1};
    const double oa2[6] = {0, 0.1, 0, 0, 0, 0};
    hand_layout(&A, 7, xa2, 3, st2, nd2, fam2, oa2);
    const int64_t ndr[6] = {2, 1, 0, 3, 1, 4};
    const double obr[4] = {0, -0.1, 0, 0};
    for (int rev = 0; rev < 2; ++rev) {
        cs_layout_free(&B);
        hand_layout(&B, 5, xb, 2, st, rev ? ndr : nd, fam, rev ? obr : ob);
        assert_int_equal(cs_layout_compose(&A, &B, &cd, &C, &err), CS_OK);
        assert_int_equal(C.nnodes, 7 + 5 - 1);
        assert_int_equal(C.ncurves, 4);
        assert_int_equal(C.curves[0].nnodes, 5);
        const double want[4] = {0, 0.1, 0.1, 0};
        printf("    B %s: joined curve offsets %.3f %.3f %.3f %.3f\n", rev ? "reversed" : "forward", C.offsets[0], C.offsets[1],
               C.offsets[2], C.offsets[3]);
        assert_true(max_abs_diff(C.offsets, want, 4) < 1e-15);
        assert_int_equal(count_joints(&C, NULL), 3);
        check_linkage(&C, rev ? "joined at a joint, B reversed" : "joined at a joint");
        cs_layout_free(&C);
    }
    cs_layout_free(&C), cs_layout_free(&A), cs_layout_free(&B);
}

int test_design_compose_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_compose_polar_identity), cmocka_unit_test(design_compose_polar_seam),
        cmocka_unit_test(design_compose_polar_rings),    cmocka_unit_test(design_compose_lattices),
        cmocka_unit_test(design_compose_rhombic),        cmocka_unit_test(design_compose_lattice_annulus),
        cmocka_unit_test(design_compose_through_node),
    };
    return cmocka_run_group_tests_name("design_compose", tests, NULL, NULL);
}
