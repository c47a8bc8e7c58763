/* Design: natural cubic splines (interpolation, natural end conditions, C² continuity,
 * derivatives against differences), constant-speed reparameterization accuracy, zero energy
 * and gradient of the flat linkage of random grid designs, JVP/VJP of q ↦ sampled polylines
 * against central differences and each other, symmetric reduced designs, invalid input. */
#include "test_util.h"
#include "design_grid.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/design.h"
#include "cshell/linkage.h"
#include "design/spline.h"

/* ---------------------------------------------------------------------------------- */
/* Splines */

static double max_abs(const double *v, int64_t n)
{
    double m = 0;
    for (int64_t k = 0; k < n; ++k) m = fmax(m, fabs(v[k]));
    return m;
}

/* n random points on a wavy curve, chord knots, fitted. */
static void random_spline(cs_test_rng *rng, int64_t n, double *y, double *u, double *M, double *work)
{
    for (int64_t i = 0; i < n; ++i)
        y[2 * i] = (double)i + cs_test_uniform(rng, -0.3, 0.3), y[2 * i + 1] = cs_test_uniform(rng, -1, 1);
    assert_true(csi_spline_chord_knots(n, y, u));
    assert_true(csi_spline_fit(n, false, u, y, M, work));
}

static void design_spline_interpolates_natural_c2(void **state)
{
    (void)state;
    cs_test_rng rng = {17};
    enum { n = 9 };
    double y[2 * n], u[n], M[2 * n], work[4 * n];
    random_spline(&rng, n, y, u, M, work);
    double interp = 0, ends = 0, c1 = 0, c2 = 0, scale = max_abs(M, 2 * n);
    for (int64_t i = 0; i < n; ++i) {
        double S[2];
        csi_spline_eval(n, u, y, M, u[i], S, NULL, NULL);
        interp = fmax(interp, hypot(S[0] - y[2 * i], S[1] - y[2 * i + 1]));
        if (i > 0 && i + 1 < n) { /* one-sided values of S', S'' at an interior knot */
            double l1[2], l2[2], r1[2], r2[2];
            csi_spline_eval_on(u, y, M, i - 1, u[i], NULL, l1, l2);
            csi_spline_eval_on(u, y, M, i, u[i], NULL, r1, r2);
            c1 = fmax(c1, hypot(l1[0] - r1[0], l1[1] - r1[1]));
            c2 = fmax(c2, hypot(l2[0] - r2[0], l2[1] - r2[1]) / scale);
        }
    }
    for (int e = 0; e < 2; ++e) {
        double S2[2];
        csi_spline_eval(n, u, y, M, e ? 1.0 : 0.0, NULL, NULL, S2);
        ends = fmax(ends, hypot(S2[0], S2[1]) / scale);
    }
    printf("    interpolation %.2e, |S''| at ends / max|M| %.2e, S' jump %.2e, S'' jump %.2e\n", interp, ends,
           c1, c2);
    assert_true(interp < 1e-14 * n);
    assert_true(ends < 1e-15);
    assert_true(c1 < 1e-12 && c2 < 1e-12);
    /* points on a straight line: the spline is that line (M = 0) */
    for (int64_t i = 0; i < n; ++i) y[2 * i] = 0.5 + 2 * (double)i * (double)i, y[2 * i + 1] = -1 + (double)i * (double)i;
    assert_true(csi_spline_chord_knots(n, y, u));
    assert_true(csi_spline_fit(n, false, u, y, M, work));
    printf("    collinear points: max |M| %.2e\n", max_abs(M, 2 * n));
    assert_true(max_abs(M, 2 * n) < 1e-11);
}

/* S' and S'' against central differences of S and S' in t. */
static void design_spline_derivatives_in_t(void **state)
{
    (void)state;
    cs_test_rng rng = {5};
    enum { n = 7 };
    double y[2 * n], u[n], M[2 * n], work[4 * n], worst1 = 0, worst2 = 0;
    random_spline(&rng, n, y, u, M, work);
    const double h = 1e-6;
    for (int k = 0; k < 40; ++k) {
        double t = cs_test_uniform(&rng, 0.01, 0.99);
        int64_t i = csi_spline_interval(n, u, t);
        double S1[2], S2[2], a[2], b[2], a1[2], b1[2];
        csi_spline_eval_on(u, y, M, i, t, NULL, S1, S2);
        csi_spline_eval_on(u, y, M, i, t + h, a, a1, NULL);
        csi_spline_eval_on(u, y, M, i, t - h, b, b1, NULL);
        double fd1[2] = {(a[0] - b[0]) / (2 * h), (a[1] - b[1]) / (2 * h)};
        double fd2[2] = {(a1[0] - b1[0]) / (2 * h), (a1[1] - b1[1]) / (2 * h)};
        worst1 = fmax(worst1, cs_test_rel_err(S1, fd1, 2, 1e-3));
        worst2 = fmax(worst2, cs_test_rel_err(S2, fd2, 2, 1e-3));
    }
    CS_CHECK_REL("S' vs central diff. of S", worst1, 2e-9);
    CS_CHECK_REL("S'' vs central diff. of S'", worst2, 2e-9);
}

/* ---------------------------------------------------------------------------------- */
/* Grid designs (tests/design_grid.h): na x nb curves with free stubs at every end. */

typedef cs_test_design_grid grid_design;

static void grid_design_build_opt(int na, int nb, double jitter, double offset, int64_t k, uint64_t seed,
                                  const cs_design_def *opt, grid_design *g)
{
    cs_test_design_grid_def gd = cs_test_design_grid_def_default();
    gd.na = na, gd.nb = nb, gd.jitter = jitter, gd.offset = offset, gd.seed = seed;
    if (opt) gd.options = *opt;
    gd.options.control_points = k;
    cs_test_design_grid_build(&gd, g);
}

static void grid_design_build(int na, int nb, double jitter, double offset, int64_t k, uint64_t seed,
                              grid_design *g)
{
    grid_design_build_opt(na, nb, jitter, offset, k, seed, NULL, g);
}

static void grid_design_free(grid_design *g) { cs_test_design_grid_free(g); }

static void design_constant_speed(void **state)
{
    (void)state;
    grid_design g;
    grid_design_build(3, 3, 0.1, 0.12, 1, 11, &g);
    double *P = cs_malloc(sizeof(double) * (size_t)cs_design_nsamples(g.d));
    /* same topology: refinement iterations 0 .. 3 at the default 16 samples, then 8 and 32 */
    const int iters[] = {0, 1, 2, 3, 2, 2}, samples[] = {16, 16, 16, 16, 8, 32};
    double dev[6];
    for (int v = 0; v < 6; ++v) {
        cs_design_def def = cs_design_def_default();
        def.nnodes = cs_design_nnodes(g.d), def.ncurves = 6, def.curves = g.curves;
        def.refine_iterations = iters[v], def.refine_samples = samples[v];
        cs_design *d = cs_design_create(&def, NULL);
        assert_non_null(d);
        assert_int_equal(cs_design_sample(d, g.q, P, &dev[v], NULL), CS_OK);
        printf("    %d iterations, %2d samples per interval: speed deviation max |‖S'‖/mean - 1| = %.3e\n", iters[v],
               samples[v], dev[v]);
        cs_design_destroy(&d);
    }
    /* arc length between consecutive linkage-edge samples (N = 10 per segment), measured on a
     * 32-times oversampled polyline (chords alone differ by the curvature, ~ κ²h²/24) */
    cs_design_def def = cs_design_def_default();
    def.nnodes = cs_design_nnodes(g.d), def.ncurves = 6, def.curves = g.curves, def.oversample = 32;
    cs_design *fine = cs_design_create(&def, NULL);
    assert_non_null(fine);
    double *F = cs_malloc(sizeof(double) * (size_t)cs_design_nsamples(fine));
    assert_int_equal(cs_design_sample(fine, g.q, F, NULL, NULL), CS_OK);
    int64_t np = cs_design_segment_npoints(fine);
    double spread = 0;
    for (int64_t s = 0; s < cs_design_nsegments(fine); ++s) {
        double lo = INFINITY, hi = 0;
        for (int64_t e = 0; e < 10; ++e) {
            double l = 0;
            for (int64_t k = 32 * e; k < 32 * (e + 1); ++k) {
                const double *a = F + 2 * (s * np + k);
                l += hypot(a[2] - a[0], a[3] - a[1]);
            }
            lo = fmin(lo, l), hi = fmax(hi, l);
        }
        spread = fmax(spread, hi / lo - 1);
    }
    printf("    default refinement: arc lengths between samples, max/min - 1 = %.3e\n", spread);
    cs_free(F);
    cs_design_destroy(&fine);
    assert_true(dev[0] > 1e-2); /* chord-length spline: far from constant speed */
    assert_true(dev[2] < 1e-3); /* stated tolerance after the default refinement */
    assert_true(dev[5] < 0.3 * dev[2] && dev[2] < 0.3 * dev[4]); /* second order in the sample spacing */
    assert_true(spread < 1e-3); /* stated tolerance: equal arc lengths */
    cs_free(P);
    grid_design_free(&g);
}

/* The flat linkage of random grid designs: zero energy and gradient at its initial state, the
 * polylines pass through the joints. */
static void design_flat_linkage_zero_energy(void **state)
{
    (void)state;
    cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    double worst_e = 0, worst_g = 0;
    for (int trial = 0; trial < 3; ++trial) {
        grid_design g;
        grid_design_build(3, 3, 0.12, 0.15, trial == 2 ? 2 : 1, 100 + (uint64_t)trial, &g);
        cs_design_linkage dl;
        cs_error err;
        if (cs_design_to_linkage_def(g.d, g.q, &pr, &dl, &err) != CS_OK) fail_msg("to_linkage_def: %s", err.message);
        /* polylines start/end exactly at their nodes */
        int64_t np = cs_design_segment_npoints(g.d);
        for (int64_t s = 0; s < cs_design_nsegments(g.d); ++s) {
            int64_t a, b;
            cs_design_segment(g.d, s, NULL, &a, &b);
            const double *p = dl.points + 3 * np * s;
            assert_true(p[0] == g.q[2 * a] && p[1] == g.q[2 * a + 1]);
            assert_true(p[3 * (np - 1)] == g.q[2 * b] && p[3 * (np - 1) + 1] == g.q[2 * b + 1]);
        }
        cs_linkage *lk = cs_linkage_create(&dl.def, &err);
        if (!lk) fail_msg("cs_linkage_create: %s", err.message);
        int64_t n = cs_linkage_nvars(lk);
        double *gr = cs_malloc(sizeof(double) * (size_t)n);
        const double *x = cs_linkage_state(lk);
        cs_rod_energy_terms t;
        double e = cs_linkage_energy(lk, x, &t);
        assert_int_equal(cs_linkage_gradient(lk, x, gr, &err), CS_OK);
        printf("    trial %d (k = %d, %lld joints, %lld vars): energy %.3e (s %.1e b %.1e t %.1e), max |grad| %.3e\n",
               trial, trial == 2 ? 2 : 1, (long long)cs_linkage_njoints(lk), (long long)n, e, t.stretch, t.bend,
               t.twist, max_abs(gr, n));
        worst_e = fmax(worst_e, e), worst_g = fmax(worst_g, max_abs(gr, n));
        assert_int_equal(cs_linkage_njoints(lk), 9);
        cs_free(gr);
        cs_linkage_destroy(&lk);
        cs_design_linkage_free(&dl);
        grid_design_free(&g);
    }
    assert_true(worst_e < 1e-24);
    assert_true(worst_g < 1e-12);
}

/* ---------------------------------------------------------------------------------- */
/* Derivatives */

static double dot(const double *a, const double *b, int64_t n)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += a[i] * b[i];
    return s;
}

/* JVP against central differences along random directions (and per-variable blocks), VJP
 * against the JVP by the adjoint identity wᵀ(J dq) = (Jᵀ w)ᵀ dq, and VJP against differences
 * of wᵀP. map: optional symmetry, differentiating z ↦ P(Q(z)). */
static void check_derivatives(cs_design *d, const cs_design_symmetry *sym, const double *x0, cs_test_rng *rng,
                              const char *name)
{
    int64_t nq = cs_design_nvars(d), nx = sym ? cs_design_symmetry_nvars(sym) : nq, nP = cs_design_nsamples(d);
    double *x = cs_malloc(sizeof(double) * (size_t)nx), *dx = cs_malloc(sizeof(double) * (size_t)nx);
    double *q = cs_malloc(sizeof(double) * (size_t)nq), *dq = cs_malloc(sizeof(double) * (size_t)nq);
    double *gq = cs_malloc(sizeof(double) * (size_t)nq), *gx = cs_malloc(sizeof(double) * (size_t)nx);
    double *Pp = cs_malloc(sizeof(double) * (size_t)nP), *Pm = cs_malloc(sizeof(double) * (size_t)nP);
    double *dP = cs_malloc(sizeof(double) * (size_t)nP), *fd = cs_malloc(sizeof(double) * (size_t)nP);
    double *w = cs_malloc(sizeof(double) * (size_t)nP);
    const double h = 1e-6;
    double jvp_err = 0, vjp_err = 0, adj_err = 0;
    for (int trial = 0; trial < 4; ++trial) {
        for (int64_t i = 0; i < nx; ++i) dx[i] = cs_test_uniform(rng, -1, 1);
        for (int64_t i = 0; i < nP; ++i) w[i] = cs_test_uniform(rng, -1, 1);
        /* J dx */
        if (sym) cs_design_symmetry_expand(sym, x0, q), cs_design_symmetry_jvp(sym, dx, dq);
        else memcpy(q, x0, sizeof(double) * (size_t)nq), memcpy(dq, dx, sizeof(double) * (size_t)nq);
        assert_int_equal(cs_design_jvp(d, q, dq, dP, NULL), CS_OK);
        assert_int_equal(cs_design_vjp(d, q, w, gq, NULL), CS_OK);
        if (sym) cs_design_symmetry_vjp(sym, gq, gx);
        else memcpy(gx, gq, sizeof(double) * (size_t)nq);
        /* central differences of P along dx */
        for (int sgn = 0; sgn < 2; ++sgn) {
            for (int64_t i = 0; i < nx; ++i) x[i] = x0[i] + (sgn ? -h : h) * dx[i];
            if (sym) cs_design_symmetry_expand(sym, x, q);
            else memcpy(q, x, sizeof(double) * (size_t)nq);
            assert_int_equal(cs_design_sample(d, q, sgn ? Pm : Pp, NULL, NULL), CS_OK);
        }
        for (int64_t i = 0; i < nP; ++i) fd[i] = (Pp[i] - Pm[i]) / (2 * h);
        jvp_err = fmax(jvp_err, cs_test_rel_err(dP, fd, (size_t)nP, 1e-12));
        /* scalar products relative to ‖w‖ ‖J dx‖ (random signs make them cancel) */
        double lhs = dot(w, dP, nP), rhs = dot(gx, dx, nx), fdw = dot(w, fd, nP);
        double scale = sqrt(dot(w, w, nP) * dot(dP, dP, nP));
        adj_err = fmax(adj_err, fabs(lhs - rhs) / scale);
        vjp_err = fmax(vjp_err, fabs(rhs - fdw) / scale);
    }
    /* one coordinate at a time (every variable's column of J) */
    double col_err = 0;
    for (int64_t v = 0; v < nx; ++v) {
        memset(dx, 0, sizeof(double) * (size_t)nx), dx[v] = 1;
        if (sym) cs_design_symmetry_expand(sym, x0, q), cs_design_symmetry_jvp(sym, dx, dq);
        else memcpy(q, x0, sizeof(double) * (size_t)nq), memcpy(dq, dx, sizeof(double) * (size_t)nq);
        assert_int_equal(cs_design_jvp(d, q, dq, dP, NULL), CS_OK);
        for (int sgn = 0; sgn < 2; ++sgn) {
            memcpy(x, x0, sizeof(double) * (size_t)nx), x[v] += sgn ? -h : h;
            if (sym) cs_design_symmetry_expand(sym, x, q);
            else memcpy(q, x, sizeof(double) * (size_t)nq);
            assert_int_equal(cs_design_sample(d, q, sgn ? Pm : Pp, NULL, NULL), CS_OK);
        }
        for (int64_t i = 0; i < nP; ++i) fd[i] = (Pp[i] - Pm[i]) / (2 * h);
        col_err = fmax(col_err, cs_test_rel_err(dP, fd, (size_t)nP, 1e-8));
    }
    char label[96];
    snprintf(label, sizeof label, "%s: JVP vs central diff. (random dirs)", name);
    CS_CHECK_REL(label, jvp_err, 5e-9);
    snprintf(label, sizeof label, "%s: JVP columns vs central diff. (%lld vars)", name, (long long)nx);
    CS_CHECK_REL(label, col_err, 1e-8);
    snprintf(label, sizeof label, "%s: VJP vs central diff. of w.P", name);
    CS_CHECK_REL(label, vjp_err, 3e-10);
    snprintf(label, sizeof label, "%s: adjoint identity w.(J dq) = (J^T w).dq", name);
    CS_CHECK_REL(label, adj_err, 1e-13);
    cs_free(x), cs_free(dx), cs_free(q), cs_free(dq), cs_free(gq), cs_free(gx), cs_free(Pp), cs_free(Pm), cs_free(dP), cs_free(fd), cs_free(w);
}

static void design_jvp_vjp_fd(void **state)
{
    (void)state;
    cs_test_rng rng = {77};
    for (int64_t k = 0; k <= 2; ++k) {
        grid_design g;
        grid_design_build(3, 3, 0.12, 0.15, k, 300 + (uint64_t)k, &g);
        char name[32];
        snprintf(name, sizeof name, "grid k=%lld", (long long)k);
        check_derivatives(g.d, NULL, g.q, &rng, name);
        grid_design_free(&g);
    }
    /* other options: no refinement; one refinement with 3 samples and oversampled polylines */
    cs_design_def opt = cs_design_def_default();
    opt.refine_iterations = 0;
    grid_design g;
    grid_design_build_opt(2, 3, 0.12, 0.15, 1, 400, &opt, &g);
    check_derivatives(g.d, NULL, g.q, &rng, "2x3 no refinement");
    grid_design_free(&g);
    opt.refine_iterations = 1, opt.refine_samples = 3, opt.oversample = 2, opt.edges_per_segment = 6;
    grid_design_build_opt(3, 2, 0.12, 0.15, 3, 401, &opt, &g);
    check_derivatives(g.d, NULL, g.q, &rng, "3x2 k=3 r=3 os=2");
    grid_design_free(&g);
}

/* The periodic spline through points on a closed wavy loop (y_{n-1} = y_0): it interpolates, and
 * S, S', S'' are continuous at every knot, point 0 ≡ point n-1 included (no natural end). */
static void design_spline_periodic_c2(void **state)
{
    (void)state;
    cs_test_rng rng = {23};
    enum { n = 10 };
    double y[2 * n], u[n], M[2 * n], work[4 * n];
    for (int64_t i = 0; i + 1 < n; ++i) {
        double th = 2 * CS_PI * (double)i / (n - 1), r = 1 + cs_test_uniform(&rng, -0.2, 0.2);
        y[2 * i] = r * cos(th), y[2 * i + 1] = 0.7 * r * sin(th);
    }
    y[2 * (n - 1)] = y[0], y[2 * (n - 1) + 1] = y[1];
    assert_true(csi_spline_chord_knots(n, y, u));
    assert_true(csi_spline_fit(n, true, u, y, M, work));
    double interp = 0, c1 = 0, c2 = 0, scale = max_abs(M, 2 * n);
    for (int64_t i = 0; i < n; ++i) {
        double S[2];
        csi_spline_eval(n, u, y, M, u[i], S, NULL, NULL);
        interp = fmax(interp, hypot(S[0] - y[2 * i], S[1] - y[2 * i + 1]));
        if (i + 1 < n) { /* one-sided values at knot i; at knot 0 the left side is the closing interval's end */
            double l1[2], l2[2], r1[2], r2[2];
            csi_spline_eval_on(u, y, M, i > 0 ? i - 1 : n - 2, i > 0 ? u[i] : u[n - 1], NULL, l1, l2);
            csi_spline_eval_on(u, y, M, i, u[i], NULL, r1, r2);
            c1 = fmax(c1, hypot(l1[0] - r1[0], l1[1] - r1[1]));
            c2 = fmax(c2, hypot(l2[0] - r2[0], l2[1] - r2[1]) / scale);
        }
    }
    printf("    periodic: interpolation %.2e, S' jump %.2e, S'' jump / max|M| %.2e (knot 0 included)\n", interp, c1, c2);
    assert_true(interp < 1e-14 * n);
    assert_true(c1 < 1e-12 && c2 < 1e-12);
    assert_true(M[0] == M[2 * (n - 1)] && M[1] == M[2 * (n - 1) + 1]);
    /* a regular polygon's periodic spline is symmetric: every |M_i| alike */
    for (int64_t i = 0; i + 1 < n; ++i) {
        double th = 2 * CS_PI * (double)i / (n - 1);
        y[2 * i] = cos(th), y[2 * i + 1] = sin(th);
    }
    y[2 * (n - 1)] = y[0], y[2 * (n - 1) + 1] = y[1];
    assert_true(csi_spline_chord_knots(n, y, u));
    assert_true(csi_spline_fit(n, true, u, y, M, work));
    double m0 = hypot(M[0], M[1]), spread = 0;
    for (int64_t i = 0; i < n; ++i) spread = fmax(spread, fabs(hypot(M[2 * i], M[2 * i + 1]) - m0));
    printf("    regular polygon: |M| %.6f, spread %.2e\n", m0, spread);
    assert_true(m0 > 0 && spread < 1e-12 * m0);
}

static void expect_create_error(const cs_design_def *def, const char *fragment);

/* Two closed rings of M nodes (radii 1, 1.6) crossed by M radial curves from a free node inside to
 * one outside, random offsets: ring i is curve i (closed), radial k is curve 2 + k. */
typedef struct ring_design {
    cs_design *d;
    double *q;
    int64_t nodes[2][8], radial[8][4];
    cs_design_curve curves[10];
} ring_design;

static void ring_design_build(int M, int64_t k, uint64_t seed, ring_design *g)
{
    assert_true(M >= 3 && M <= 8);
    for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < M; ++j) g->nodes[i][j] = i * M + j;
        g->curves[i] = (cs_design_curve){M, g->nodes[i], true};
    }
    for (int j = 0; j < M; ++j) {
        g->radial[j][0] = 2 * M + j, g->radial[j][1] = j, g->radial[j][2] = M + j, g->radial[j][3] = 3 * M + j;
        g->curves[2 + j] = (cs_design_curve){4, g->radial[j], false};
    }
    cs_design_def def = cs_design_def_default();
    def.nnodes = 4 * M, def.ncurves = 2 + M, def.curves = g->curves, def.control_points = k;
    cs_error err;
    g->d = cs_design_create(&def, &err);
    if (!g->d) fail_msg("cs_design_create: %s", err.message);
    int64_t nq = cs_design_nvars(g->d);
    g->q = cs_calloc((size_t)nq, sizeof(double));
    cs_test_rng rng = {seed};
    const double r[4] = {1.0, 1.6, 0.6, 2.1}; /* rings, then the free ends inside and outside */
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < M; ++j) {
            double th = 2 * CS_PI * j / M + cs_test_uniform(&rng, -0.05, 0.05);
            g->q[2 * (i * M + j)] = r[i] * cos(th), g->q[2 * (i * M + j) + 1] = r[i] * sin(th);
        }
    for (int64_t i = 2 * cs_design_nnodes(g->d); i < nq; ++i) g->q[i] = cs_test_uniform(&rng, -0.02, 0.02);
    /* ring segments bulge outward (right of the chord) by about the arc's sagitta */
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < M; ++j)
            for (int64_t c = 0; c < k; ++c) {
                double f = (double)(c + 1) / (double)(k + 1), half = CS_PI / M;
                g->q[cs_design_offset_index(g->d, i * M + j) + c] -= r[i] * (cos(half * (2 * f - 1)) - cos(half));
            }
}

static void ring_design_free(ring_design *g)
{
    cs_design_destroy(&g->d);
    cs_free(g->q);
}

/* A closed curve: M segments (the closing one last, back to the first node), every segment's
 * polyline from its node to the next; the flat linkage builds with closed rods and rests with zero
 * energy; the curve is smooth across its first node like at the others (near-circular rings: the
 * sampled polylines turn at node 0 by about one sample step of a circle, no kink); JVP and VJP
 * against central differences. */
static void design_closed_curves(void **state)
{
    (void)state;
    ring_design g;
    ring_design_build(5, 1, 41, &g);
    assert_int_equal(cs_design_nsegments(g.d), 2 * 5 + 5 * 3);
    assert_true(cs_design_curve_closed(g.d, 0) && !cs_design_curve_closed(g.d, 2));
    int64_t c, a, b;
    cs_design_segment(g.d, 4, &c, &a, &b);
    assert_int_equal(c, 0), assert_int_equal(a, 4), assert_int_equal(b, 0);
    cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    cs_design_linkage dl;
    cs_error err;
    if (cs_design_to_linkage_def(g.d, g.q, &pr, &dl, &err) != CS_OK) fail_msg("%s", err.message);
    assert_int_equal(dl.def.segments[4].joint_end, dl.def.segments[0].joint_start);
    /* tangent turn at node 0 between the closing segment's last piece and the first's first piece,
     * against the same at node 1 (both small for a smooth curve: one sample step's turn) */
    int64_t np = cs_design_segment_npoints(g.d);
    double turn[2];
    for (int at = 0; at < 2; ++at) {
        const double *p = dl.points + 3 * np * (at == 0 ? 4 : 0), *q = dl.points + 3 * np * (at == 0 ? 0 : 1);
        double t0 = atan2(p[3 * (np - 1) + 1] - p[3 * (np - 2) + 1], p[3 * (np - 1)] - p[3 * (np - 2)]);
        double t1 = atan2(q[4] - q[1], q[3] - q[0]);
        turn[at] = fabs(remainder(t1 - t0, 2 * CS_PI));
    }
    printf("    turning angle across node 0 %.4f rad, across node 1 %.4f rad (a circle's step: %.4f)\n", turn[0],
           turn[1], 2 * CS_PI / (5.0 * (double)(np - 1)));
    assert_true(turn[0] < 0.13 && fabs(turn[0] - turn[1]) < 0.01);
    cs_linkage *lk = cs_linkage_create(&dl.def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    int64_t n = cs_linkage_nvars(lk);
    double *gr = cs_malloc(sizeof(double) * (size_t)n);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    assert_int_equal(cs_linkage_gradient(lk, cs_linkage_state(lk), gr, &err), CS_OK);
    printf("    flat linkage with closed rods: %lld rods, energy %.3e, max |grad| %.3e\n",
           (long long)cs_linkage_nrods(lk), e, max_abs(gr, n));
    assert_int_equal(cs_linkage_nrods(lk), 7);
    assert_true(e < 1e-24 && max_abs(gr, n) < 1e-12);
    cs_free(gr);
    cs_linkage_destroy(&lk);
    cs_design_linkage_free(&dl);
    cs_test_rng rng = {88};
    check_derivatives(g.d, NULL, g.q, &rng, "closed rings k=1");
    /* a closed curve of two nodes, and one with a node on it alone (no end may be free) */
    cs_design_def def = cs_design_def_default();
    def.nnodes = 4 * 5, def.ncurves = 7, def.curves = g.curves;
    g.curves[0].nnodes = 2;
    expect_create_error(&def, "closed curve 0 has 2 nodes (needs at least 3)");
    int64_t skip[3] = {10, 0, 15}; /* radial curve 0 passes the outer ring by */
    g.curves[0].nnodes = 5, g.curves[2].nodes = skip, g.curves[2].nnodes = 3;
    expect_create_error(&def, "node 5 on closed curve 1 crosses no other curve");
    g.curves[2].nodes = g.radial[0], g.curves[2].nnodes = 4;
    ring_design_free(&g);
    ring_design_build(4, 2, 42, &g);
    check_derivatives(g.d, NULL, g.q, &rng, "closed rings k=2");
    ring_design_free(&g);
}

/* Six copies of one curve around a centre: curve c runs A_c → X_c → X_{c+1} → B_c, so X_c
 * joins curves c-1 and c (a closed ring of rods, bipartite for an even count). */
static void design_symmetry_rotational(void **state)
{
    (void)state;
    enum { ncop = 6, k = 2 };
    int64_t nodes[ncop][4], node_base[3 * ncop], node_copy[3 * ncop], offset_base[3 * k * ncop];
    cs_design_curve curves[ncop];
    for (int c = 0; c < ncop; ++c) {
        nodes[c][0] = 3 * c, nodes[c][1] = 3 * c + 1, nodes[c][2] = 3 * ((c + 1) % ncop) + 1, nodes[c][3] = 3 * c + 2;
        curves[c].nnodes = 4, curves[c].nodes = nodes[c], curves[c].closed = false;
        for (int b = 0; b < 3; ++b) node_base[3 * c + b] = b, node_copy[3 * c + b] = c;
        for (int o = 0; o < 3 * k; ++o) offset_base[3 * k * c + o] = o;
    }
    cs_design_def def = cs_design_def_default();
    def.nnodes = 3 * ncop, def.ncurves = ncop, def.curves = curves, def.control_points = k;
    cs_error err;
    cs_design *d = cs_design_create(&def, &err);
    if (!d) fail_msg("design: %s", err.message);
    cs_design_symmetry_def sd = cs_design_symmetry_def_default();
    sd.ncopies = ncop, sd.centre[0] = 0.3, sd.centre[1] = -0.2;
    sd.nbase_nodes = 3, sd.nbase_offsets = 3 * k;
    sd.node_base = node_base, sd.node_copy = node_copy, sd.offset_base = offset_base;
    cs_design_symmetry *sym = cs_design_symmetry_create(d, &sd, &err);
    if (!sym) fail_msg("symmetry: %s", err.message);
    assert_int_equal(cs_design_symmetry_nvars(sym), 6 + 3 * k);
    /* base: X_0 on the unit circle about the centre, X_1 the next one; A_0 before X_0, B_0 past X_1 */
    double a1 = 2 * CS_PI / ncop, X0[2] = {1, 0}, X1[2] = {cos(a1), sin(a1)};
    double z[6 + 3 * k];
    for (int c = 0; c < 2; ++c) {
        z[2 + c] = sd.centre[c] + X0[c];
        z[c] = z[2 + c] - 0.4 * (X1[c] - X0[c]);
        z[4 + c] = sd.centre[c] + X1[c] + 0.4 * (X1[c] - X0[c]);
    }
    cs_test_rng rng = {9};
    for (int o = 0; o < 3 * k; ++o) z[6 + o] = cs_test_uniform(&rng, -0.08, 0.08);
    /* the expanded design has the rotational symmetry: copy c's X node is X_0 turned by c a1 */
    int64_t nq = cs_design_nvars(d);
    double *q = cs_malloc(sizeof(double) * (size_t)nq);
    cs_design_symmetry_expand(sym, z, q);
    double sym_err = 0;
    for (int c = 0; c < ncop; ++c) {
        double a = c * a1, x = q[2 * (3 * c + 1)] - sd.centre[0], y = q[2 * (3 * c + 1) + 1] - sd.centre[1];
        sym_err = fmax(sym_err, hypot(x - cos(a), y - sin(a)));
    }
    printf("    expanded X nodes off the rotated base: %.2e\n", sym_err);
    assert_true(sym_err < 1e-14);
    check_derivatives(d, sym, z, &rng, "6-fold symmetry");
    /* detection from the expanded layout finds the same reduction, and Q(reduce(q)) = q */
    cs_design_symmetry *det = cs_design_symmetry_detect(d, q, ncop, sd.centre, 1e-9, &err);
    if (!det) fail_msg("detect: %s", err.message);
    assert_int_equal(cs_design_symmetry_nvars(det), 6 + 3 * k);
    assert_int_equal(cs_design_symmetry_ncopies(det), ncop);
    double zr[6 + 3 * k], *qr = cs_malloc(sizeof(double) * (size_t)nq);
    double round = cs_design_symmetry_project(det, q, zr, qr);
    printf("    detected 6-fold symmetry: Q(reduce(q)) - q = %.2e\n", round);
    assert_true(round < 1e-14);
    cs_design_symmetry_destroy(&det);
    /* what breaks it: the wrong order, the wrong centre, one node moved, one offset changed */
    const double origin[2] = {0, 0};
    assert_null(cs_design_symmetry_detect(d, q, 4, sd.centre, 1e-9, &err));
    printf("    order 4: %s\n", err.message);
    assert_null(cs_design_symmetry_detect(d, q, ncop, origin, 1e-9, &err));
    printf("    centre 0: %s\n", err.message);
    memcpy(qr, q, sizeof(double) * (size_t)nq), qr[7] += 1e-6;
    assert_null(cs_design_symmetry_detect(d, qr, ncop, sd.centre, 1e-9, &err));
    if (!strstr(err.message, "node")) fail_msg("%s", err.message);
    memcpy(qr, q, sizeof(double) * (size_t)nq), qr[nq - 1] += 1e-6;
    assert_null(cs_design_symmetry_detect(d, qr, ncop, sd.centre, 1e-9, &err));
    printf("    offset changed: %s\n", err.message);
    if (!strstr(err.message, "offset")) fail_msg("%s", err.message);
    cs_free(qr);
    /* and its flat linkage rests stress-free */
    cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    cs_design_linkage dl;
    if (cs_design_to_linkage_def(d, q, &pr, &dl, &err) != CS_OK) fail_msg("to_linkage_def: %s", err.message);
    cs_linkage *lk = cs_linkage_create(&dl.def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    int64_t n = cs_linkage_nvars(lk);
    double *gr = cs_malloc(sizeof(double) * (size_t)n);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    assert_int_equal(cs_linkage_gradient(lk, cs_linkage_state(lk), gr, NULL), CS_OK);
    printf("    ring linkage (%lld joints): energy %.3e, max |grad| %.3e\n", (long long)cs_linkage_njoints(lk), e,
           max_abs(gr, n));
    assert_true(e < 1e-24 && max_abs(gr, n) < 1e-12);
    cs_free(gr), cs_free(q);
    cs_linkage_destroy(&lk);
    cs_design_linkage_free(&dl);
    cs_design_symmetry_destroy(&sym);
    cs_design_destroy(&d);
}

/* ---------------------------------------------------------------------------------- */
/* Invalid input */

static void expect_create_error(const cs_design_def *def, const char *fragment)
{
    cs_error err;
    cs_error_clear(&err);
    cs_design *d = cs_design_create(def, &err);
    if (d) {
        cs_design_destroy(&d);
        fail_msg("expected an error containing \"%s\"", fragment);
    }
    printf("    rejected: %s\n", err.message);
    assert_int_equal(err.status, CS_ERR_INVALID);
    if (!strstr(err.message, fragment)) fail_msg("message \"%s\" lacks \"%s\"", err.message, fragment);
}

static void design_invalid_input(void **state)
{
    (void)state;
    int64_t c0[] = {0, 1, 2}, c1[] = {3, 1, 4}, one[] = {0};
    cs_design_curve curves[2] = {{3, c0, false}, {3, c1, false}};
    cs_design_def def = cs_design_def_default();
    def.nnodes = 5, def.ncurves = 2, def.curves = curves;
    cs_design *d = cs_design_create(&def, NULL);
    assert_non_null(d);
    double q[2 * 5 + 4] = {-1, 0, 0, 0, 1, 0, 0, -1, 0, 1, 0.1, -0.1, 0.05, 0};
    double *P = cs_malloc(sizeof(double) * (size_t)cs_design_nsamples(d));
    cs_error err;
    assert_int_equal(cs_design_sample(d, q, P, NULL, &err), CS_OK);
    double bad[14];
    memcpy(bad, q, sizeof q), bad[11] = NAN;
    assert_int_equal(cs_design_sample(d, bad, P, NULL, &err), CS_ERR_INVALID);
    printf("    rejected: %s\n", err.message);
    assert_non_null(strstr(err.message, "not finite"));
    memcpy(bad, q, sizeof q), bad[2] = -1, bad[3] = 0; /* node 1 onto node 0 */
    assert_int_equal(cs_design_sample(d, bad, P, NULL, &err), CS_ERR_INVALID);
    printf("    rejected: %s\n", err.message);
    assert_non_null(strstr(err.message, "coincide"));
    cs_design_linkage dl;
    cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    assert_int_equal(cs_design_to_linkage_def(d, bad, &pr, &dl, &err), CS_ERR_INVALID);
    assert_null(dl.segments);
    double dq[14] = {0}, g[14];
    assert_int_equal(cs_design_jvp(d, bad, dq, P, &err), CS_ERR_INVALID);
    assert_int_equal(cs_design_vjp(d, bad, P, g, &err), CS_ERR_INVALID);
    cs_free(P);
    cs_design_destroy(&d);
    assert_null(d);

    cs_design_curve short_curve[2] = {{1, one, false}, {3, c1, false}};
    def.curves = short_curve;
    expect_create_error(&def, "needs at least 2");
    int64_t twice[] = {0, 1, 0};
    cs_design_curve tw[2] = {{3, twice, false}, {3, c1, false}};
    def.curves = tw;
    expect_create_error(&def, "twice");
    int64_t outside[] = {0, 1, 7};
    cs_design_curve out_of_range[2] = {{3, outside, false}, {3, c1, false}};
    def.curves = out_of_range;
    expect_create_error(&def, "out of range");
    int64_t lonely[] = {3, 2, 4};
    cs_design_curve no_joint[2] = {{3, c0, false}, {3, lonely, false}};
    def.curves = no_joint;
    expect_create_error(&def, "crosses no other curve");
    def.curves = curves, def.nnodes = 6;
    expect_create_error(&def, "lies on no curve");
    def.nnodes = 5, def.edges_per_segment = 3;
    expect_create_error(&def, "edges_per_segment");
    def.edges_per_segment = 10, def.refine_samples = 0;
    expect_create_error(&def, "refine_samples");
    expect_create_error(NULL, "NULL");
}

int test_design_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_spline_interpolates_natural_c2),
        cmocka_unit_test(design_spline_derivatives_in_t),
        cmocka_unit_test(design_spline_periodic_c2),
        cmocka_unit_test(design_closed_curves),
        cmocka_unit_test(design_constant_speed),
        cmocka_unit_test(design_flat_linkage_zero_energy),
        cmocka_unit_test(design_jvp_vjp_fd),
        cmocka_unit_test(design_symmetry_rotational),
        cmocka_unit_test(design_invalid_input),
    };
    return cmocka_run_group_tests_name("design", tests, NULL, NULL);
}
