/* Tests of the B-spline patches: derivatives against central differences (polynomial, rational,
 * repeated knots, mixed degrees), values against the Bernstein form and exact shapes, partition of
 * unity, area against closed forms, the sampled mesh, the least-squares fit, the named shapes and
 * every refused definition with its message. */
#include <string.h>

#include "cshell/surface.h"
#include "cshell/surface_shape.h"
#include "test_alloc.h"
#include "test_util.h"

/* A random patch: degrees p, q, n_u × n_v control points, random non-uniform clamped knots (with
 * one interior knot doubled when `doubled`), optional random weights in [0.5, 2]. */
typedef struct rand_patch {
    double tu[64], tv[64], P[3 * 256], W[256];
    cs_surface_def def;
} rand_patch;

static void random_knots(cs_test_rng *rng, int p, int64_t n, bool doubled, double *t)
{
    int64_t inner = n - p - 1;
    double x[32];
    for (int64_t k = 0; k < inner; ++k) x[k] = cs_test_uniform(rng, 0.05, 0.95);
    for (int64_t a = 0; a < inner; ++a) /* sort */
        for (int64_t b = a + 1; b < inner; ++b)
            if (x[b] < x[a]) {
                double s = x[a];
                x[a] = x[b], x[b] = s;
            }
    if (doubled && inner >= 2) x[inner / 2] = x[inner / 2 - 1];
    for (int64_t k = 0; k <= p; ++k) t[k] = 0, t[n + k] = 1;
    for (int64_t k = 0; k < inner; ++k) t[p + 1 + k] = x[k];
}

static cs_surface *make_random(rand_patch *r, cs_test_rng *rng, int p, int q, int64_t nu, int64_t nv, bool doubled,
                               bool rational)
{
    random_knots(rng, p, nu, doubled, r->tu);
    random_knots(rng, q, nv, doubled, r->tv);
    for (int64_t k = 0; k < nu * nv; ++k) {
        int64_t i = k % nu, j = k / nu;
        r->P[3 * k] = (double)i / (double)(nu - 1) + cs_test_uniform(rng, -0.05, 0.05);
        r->P[3 * k + 1] = (double)j / (double)(nv - 1) + cs_test_uniform(rng, -0.05, 0.05);
        r->P[3 * k + 2] = cs_test_uniform(rng, -0.3, 0.3);
        r->W[k] = cs_test_uniform(rng, 0.5, 2.0);
    }
    r->def = cs_surface_def_default();
    r->def.degree[0] = p, r->def.degree[1] = q, r->def.ncontrol[0] = nu, r->def.ncontrol[1] = nv;
    r->def.knots[0] = r->tu, r->def.knots[1] = r->tv, r->def.points = r->P, r->def.weights = rational ? r->W : NULL;
    cs_error err;
    cs_surface *s = cs_surface_create(&r->def, &err);
    if (!s) fail_msg("cs_surface_create: %s", err.message);
    return s;
}

/* A random parameter at least 5e-4 from every knot of t (the differences stay in one span). */
static double away_from_knots(cs_test_rng *rng, const double *t, int64_t m)
{
    for (;;) {
        double x = cs_test_uniform(rng, 0.01, 0.99);
        bool ok = true;
        for (int64_t k = 0; k < m; ++k) ok = ok && fabs(x - t[k]) > 5e-4;
        if (ok) return x;
    }
}

/* Fourth-order central difference of the 3-vector f along one parameter: the values at
 * -2h, -h, +h, +2h. */
static void central4(const double *m2, const double *m1, const double *p1, const double *p2, double h, double *out)
{
    for (int i = 0; i < 3; ++i) out[i] = (8 * (p1[i] - m1[i]) - (p2[i] - m2[i])) / (12 * h);
}

/* First derivatives against fourth-order central differences of S, second ones against those of
 * the first (h = 1e-4), over many points of several patches. */
static void surface_derivatives_match_finite_differences(void **state)
{
    (void)state;
    cs_test_rng rng = {99};
    static const struct {
        int p, q;
        int64_t nu, nv;
        bool doubled, rational;
        const char *label;
    } cases[] = {
        {3, 3, 7, 6, false, false, "bicubic"},
        {3, 3, 8, 7, true, false, "bicubic, a doubled knot"},
        {2, 2, 6, 5, false, true, "rational biquadratic"},
        {3, 2, 7, 6, true, true, "rational (3, 2), doubled knots"},
        {1, 4, 4, 7, false, true, "rational (1, 4)"},
        {5, 3, 9, 6, false, false, "(5, 3)"},
    };
    const double h = 1e-4;
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        rand_patch r;
        cs_surface *s = make_random(&r, &rng, cases[c].p, cases[c].q, cases[c].nu, cases[c].nv, cases[c].doubled,
                                    cases[c].rational);
        double e1 = 0, e2 = 0;
        for (int k = 0; k < 40; ++k) {
            double u = away_from_knots(&rng, r.tu, cases[c].nu + cases[c].p + 1);
            double v = away_from_knots(&rng, r.tv, cases[c].nv + cases[c].q + 1);
            cs_surface_point x, U[4], V[4];
            static const double off[4] = {-2, -1, 1, 2};
            cs_surface_eval(s, u, v, &x);
            for (int m = 0; m < 4; ++m) cs_surface_eval(s, u + off[m] * h, v, &U[m]), cs_surface_eval(s, u, v + off[m] * h, &V[m]);
            double fd[6][3];
            central4(U[0].S, U[1].S, U[2].S, U[3].S, h, fd[0]);
            central4(V[0].S, V[1].S, V[2].S, V[3].S, h, fd[1]);
            central4(U[0].Su, U[1].Su, U[2].Su, U[3].Su, h, fd[2]);
            central4(V[0].Su, V[1].Su, V[2].Su, V[3].Su, h, fd[3]);
            central4(U[0].Sv, U[1].Sv, U[2].Sv, U[3].Sv, h, fd[4]);
            central4(V[0].Sv, V[1].Sv, V[2].Sv, V[3].Sv, h, fd[5]);
            const double *an[6] = {x.Su, x.Sv, x.Suu, x.Suv, x.Suv, x.Svv};
            e1 = fmax(e1, fmax(cs_test_rel_err(an[0], fd[0], 3, 1e-3), cs_test_rel_err(an[1], fd[1], 3, 1e-3)));
            for (int d = 2; d < 6; ++d) e2 = fmax(e2, cs_test_rel_err(an[d], fd[d], 3, 1e-2));
        }
        char label[96];
        snprintf(label, sizeof label, "%s: Su, Sv", cases[c].label);
        CS_CHECK_REL(label, e1, 1e-10);
        snprintf(label, sizeof label, "%s: Suu, Suv, Svv", cases[c].label);
        CS_CHECK_REL(label, e2, 5e-10);
        cs_surface_destroy(&s);
    }
}

static double bernstein(int n, int i, double t, int deriv)
{
    /* B_{i,n}(t) and its first two derivatives (B' = n (B_{i-1,n-1} - B_{i,n-1})) */
    if (i < 0 || i > n) return 0;
    if (deriv > 0) return n == 0 ? 0 : n * (bernstein(n - 1, i - 1, t, deriv - 1) - bernstein(n - 1, i, t, deriv - 1));
    double c = 1;
    for (int k = 1; k <= i; ++k) c = c * (n - i + k) / k;
    return c * pow(t, i) * pow(1 - t, n - i);
}

/* A single-span patch (a Bézier patch) agrees with the Bernstein form, values and derivatives; a
 * constant net gives a constant patch (partition of unity), also rational; a net on a plane keeps
 * the patch on it. */
static void surface_values_follow_the_bernstein_form(void **state)
{
    (void)state;
    cs_test_rng rng = {5};
    rand_patch r;
    double tu[8] = {0, 0, 0, 0, 1, 1, 1, 1}, tv[6] = {0, 0, 0, 1, 1, 1};
    cs_surface *s = make_random(&r, &rng, 3, 2, 4, 3, false, false);
    cs_surface_destroy(&s);
    r.def.knots[0] = tu, r.def.knots[1] = tv;
    cs_error err;
    s = cs_surface_create(&r.def, &err);
    assert_non_null(s);
    double worst = 0;
    for (int k = 0; k < 30; ++k) {
        double u = cs_test_uniform(&rng, 0, 1), v = cs_test_uniform(&rng, 0, 1);
        cs_surface_point x;
        cs_surface_eval(s, u, v, &x);
        const double *got[6] = {x.S, x.Su, x.Sv, x.Suu, x.Suv, x.Svv};
        static const int du[6] = {0, 1, 0, 2, 1, 0}, dv[6] = {0, 0, 1, 0, 1, 2};
        for (int m = 0; m < 6; ++m) {
            double want[3] = {0, 0, 0};
            for (int j = 0; j < 3; ++j)
                for (int i = 0; i < 4; ++i) {
                    double b = bernstein(3, i, u, du[m]) * bernstein(2, j, v, dv[m]);
                    for (int c = 0; c < 3; ++c) want[c] += b * r.P[3 * (4 * j + i) + c];
                }
            worst = fmax(worst, cs_test_rel_err(got[m], want, 3, 1));
        }
    }
    CS_CHECK_REL("Bezier patch vs Bernstein form (S and derivatives)", worst, 2e-14);
    cs_surface_destroy(&s);

    /* constant and planar nets, rational, with a doubled knot */
    s = make_random(&r, &rng, 3, 3, 8, 7, true, true);
    cs_surface_destroy(&s);
    for (int64_t k = 0; k < 56; ++k) r.P[3 * k] = 0.7, r.P[3 * k + 1] = -1.5, r.P[3 * k + 2] = 2.25;
    s = cs_surface_create(&r.def, &err);
    double dev = 0;
    for (int k = 0; k < 50; ++k) {
        cs_surface_point x;
        cs_surface_eval(s, cs_test_uniform(&rng, 0, 1), cs_test_uniform(&rng, 0, 1), &x);
        dev = fmax(dev, fabs(x.S[0] - 0.7) + fabs(x.S[1] + 1.5) + fabs(x.S[2] - 2.25));
        for (int c = 0; c < 3; ++c)
            dev = fmax(dev, fabs(x.Su[c]) + fabs(x.Sv[c]) + fabs(x.Suu[c]) + fabs(x.Suv[c]) + fabs(x.Svv[c]));
    }
    printf("    constant rational net: largest deviation %.3e\n", dev);
    assert_true(dev < 1e-12);
    cs_surface_destroy(&s);
    for (int64_t k = 0; k < 56; ++k) r.P[3 * k + 2] = 0.5 * r.P[3 * k] - 0.25 * r.P[3 * k + 1] + 0.1;
    s = cs_surface_create(&r.def, &err);
    dev = 0;
    for (int k = 0; k < 50; ++k) {
        cs_surface_point x;
        cs_surface_eval(s, cs_test_uniform(&rng, 0, 1), cs_test_uniform(&rng, 0, 1), &x);
        dev = fmax(dev, fabs(x.S[2] - (0.5 * x.S[0] - 0.25 * x.S[1] + 0.1)));
        dev = fmax(dev, fabs(x.Suv[2] - (0.5 * x.Suv[0] - 0.25 * x.Suv[1])));
    }
    printf("    planar rational net: largest distance to the plane %.3e\n", dev);
    assert_true(dev < 1e-12);
    /* the ends of the domain and clamping: S(0, 0) and S(1, 1) are the corner control points */
    double a[3], b[3];
    cs_surface_position(s, 0, 0, a), cs_surface_position(s, 1, 1, b);
    assert_true(fabs(a[0] - r.P[0]) < 1e-15 && fabs(b[1] - r.P[3 * 55 + 1]) < 1e-15);
    cs_surface_position(s, -3, 7, a), cs_surface_position(s, 0, 1, b);
    assert_memory_equal(a, b, sizeof a);
    cs_surface_destroy(&s);
}

/* The exact shapes: the vault's points lie on its circle with the given span and rise, the saddle
 * follows its formula; areas against closed forms (vault: arc length × length; a flat square). */
static void surface_exact_shapes_and_areas(void **state)
{
    (void)state;
    cs_error err;
    cs_surface_shape_def d = cs_surface_shape_def_default(CS_SURFACE_VAULT);
    d.size = 2, d.height = 0.6, d.length = 3;
    cs_surface *s = cs_surface_shape(&d, NULL, &err);
    assert_non_null(s);
    double R = (1 + 0.36) / 1.2, zc = 0.6 - R, dev = 0;
    for (int k = 0; k <= 100; ++k) {
        double x[3];
        cs_surface_position(s, k / 100.0, 0.3, x);
        dev = fmax(dev, fabs(hypot(x[0], x[2] - zc) - R) + fabs(x[1] - 3 * (0.3 - 0.5)));
    }
    double apex[3], end[3];
    cs_surface_position(s, 0.5, 0.5, apex), cs_surface_position(s, 1, 0, end);
    printf("    vault: distance to the circle %.3e, apex z %.17g, end (%.17g, %.17g)\n", dev, apex[2], end[0], end[2]);
    assert_true(dev < 1e-14);
    assert_true(fabs(apex[2] - 0.6) < 1e-15 && fabs(end[0] - 1) < 1e-15 && fabs(end[2]) < 1e-15);
    double phi = atan2(1, R - 0.6), area = cs_surface_area(s), want = 2 * R * phi * 3;
    CS_CHECK_REL("vault area vs arc length x length", fabs(area - want) / want, 2e-14);
    cs_surface_destroy(&s);

    d = cs_surface_shape_def_default(CS_SURFACE_SADDLE);
    d.size = 1.5, d.height = 0.4;
    s = cs_surface_shape(&d, NULL, &err);
    dev = 0;
    cs_test_rng rng = {3};
    for (int k = 0; k < 50; ++k) {
        double u = cs_test_uniform(&rng, 0, 1), v = cs_test_uniform(&rng, 0, 1), x[3];
        cs_surface_position(s, u, v, x);
        double a = 2 * u - 1, b = 2 * v - 1;
        dev = fmax(dev, fabs(x[0] - 1.5 * (u - 0.5)) + fabs(x[1] - 1.5 * (v - 0.5)) + fabs(x[2] - 0.4 * (a * a - b * b)));
    }
    printf("    saddle: largest deviation from z = h((2u-1)^2 - (2v-1)^2): %.3e\n", dev);
    assert_true(dev < 1e-15);
    cs_surface_destroy(&s);

    /* a flat bicubic square with non-uniform knots (a non-uniform speed): area size² */
    rand_patch r;
    s = make_random(&r, &rng, 3, 3, 7, 6, true, true);
    cs_surface_destroy(&s);
    for (int64_t k = 0; k < 42; ++k) r.P[3 * k + 2] = 0;
    s = cs_surface_create(&r.def, &err);
    double lo[3], hi[3];
    cs_surface_bbox(s, lo, hi);
    assert_true(lo[2] == 0 && hi[2] == 0 && lo[0] < 0.06 && hi[0] > 0.94);
    cs_surface_destroy(&s);
    double sq[12] = {0, 0, 0, 2, 0, 0, 0, 2, 0, 2, 2, 0}, t[4] = {0, 0, 1, 1};
    cs_surface_def q = cs_surface_def_default();
    q.degree[0] = q.degree[1] = 1, q.ncontrol[0] = q.ncontrol[1] = 2, q.knots[0] = q.knots[1] = t, q.points = sq;
    s = cs_surface_create(&q, &err);
    CS_CHECK_REL("bilinear square area", fabs(cs_surface_area(s) - 4) / 4, 1e-14);
    double n[3];
    assert_true(cs_surface_normal(s, 0.3, 0.6, n));
    assert_true(fabs(n[2] - 1) < 1e-15);
    cs_surface_destroy(&s);
}

/* The mesh samples the patch at its uv grid, is oriented by Su × Sv and drops collapsed cells. */
static void surface_mesh_samples_the_patch(void **state)
{
    (void)state;
    cs_error err;
    cs_surface_shape_def d = cs_surface_shape_def_default(CS_SURFACE_SADDLE);
    cs_surface *s = cs_surface_shape(&d, NULL, &err);
    cs_trimesh *m = cs_surface_mesh(s, 6, 4, &err);
    assert_non_null(m);
    assert_int_equal(cs_trimesh_nvertices(m), 35);
    assert_int_equal(cs_trimesh_ntriangles(m), 48);
    const double *x = cs_trimesh_vertices(m), *uv = cs_trimesh_uvs(m);
    for (int64_t k = 0; k < 35; ++k) {
        double p[3];
        cs_surface_position(s, uv[2 * k], uv[2 * k + 1], p);
        assert_memory_equal(p, x + 3 * k, sizeof p);
    }
    assert_true(uv[2 * 8] == 1.0 / 6 && uv[2 * 8 + 1] == 0.25);
    for (int64_t t = 0; t < 48; ++t) {
        const int64_t *c = cs_trimesh_triangles(m) + 3 * t;
        double n[3], sn[3];
        cs_trimesh_normal(m, t, n);
        double u = (uv[2 * c[0]] + uv[2 * c[1]] + uv[2 * c[2]]) / 3, v = (uv[2 * c[0] + 1] + uv[2 * c[1] + 1] + uv[2 * c[2] + 1]) / 3;
        cs_surface_normal(s, u, v, sn);
        assert_true(n[0] * sn[0] + n[1] * sn[1] + n[2] * sn[2] > 0.9);
    }
    cs_trimesh_destroy(&m);
    assert_null(cs_surface_mesh(s, 0, 4, &err));
    assert_string_equal(err.message, "surface mesh: 0 x 4 cells: each count must be in 1..4096");
    cs_surface_destroy(&s);
    /* a pole: the whole row v = 0 of the net at one point (a cone), its cells collapse */
    double P[18] = {0, 0, 1, 0, 0, 1, 0, 0, 1, -1, 0, 0, 0, 1, 0, 1, 0, 0}, tu[6] = {0, 0, 0, 1, 1, 1}, tv[4] = {0, 0, 1, 1};
    cs_surface_def c = cs_surface_def_default();
    c.degree[0] = 2, c.degree[1] = 1, c.ncontrol[0] = 3, c.ncontrol[1] = 2, c.knots[0] = tu, c.knots[1] = tv, c.points = P;
    s = cs_surface_create(&c, &err);
    assert_false(cs_surface_normal(s, 0.4, 0, (double[3]){0}));
    m = cs_surface_mesh(s, 5, 3, &err);
    assert_non_null(m);
    printf("    cone: %lld of 30 triangles kept (%lld dropped at the pole)\n", (long long)cs_trimesh_ntriangles(m),
           (long long)cs_trimesh_ndropped(m));
    assert_int_equal(cs_trimesh_ndropped(m), 5);
    cs_trimesh_destroy(&m);
    cs_surface_destroy(&s);
}

/* The fit reproduces a patch of its own space (same clamped uniform knots) to rounding, and
 * approximates the dome's sphere; bad fits are refused. */
static void surface_fit_reproduces_and_approximates(void **state)
{
    (void)state;
    cs_test_rng rng = {11};
    double tu[11], tv[10], P[3 * 42];
    for (int k = 0; k < 11; ++k) tu[k] = k <= 3 ? 0 : (k >= 7 ? 1 : (k - 3) / 4.0);
    for (int k = 0; k < 10; ++k) tv[k] = k <= 3 ? 0 : (k >= 6 ? 1 : (k - 3) / 3.0);
    for (int k = 0; k < 3 * 42; ++k) P[k] = cs_test_uniform(&rng, -1, 1);
    cs_surface_def d = cs_surface_def_default();
    d.ncontrol[0] = 7, d.ncontrol[1] = 6, d.knots[0] = tu, d.knots[1] = tv, d.points = P;
    cs_error err;
    cs_surface *s = cs_surface_create(&d, &err);
    enum { MU = 23, MV = 17 };
    double X[3 * MU * MV];
    for (int j = 0; j < MV; ++j)
        for (int i = 0; i < MU; ++i) cs_surface_position(s, i / (MU - 1.0), j / (MV - 1.0), X + 3 * (j * MU + i));
    cs_surface_fit_def f = cs_surface_fit_def_default();
    f.nsamples[0] = MU, f.nsamples[1] = MV, f.samples = X, f.ncontrol[0] = 7, f.ncontrol[1] = 6;
    double e = -1;
    cs_surface *g = cs_surface_fit(&f, &e, &err);
    assert_non_null(g);
    double dp = 0;
    for (int k = 0; k < 3 * 42; ++k) dp = fmax(dp, fabs(cs_surface_points(g)[k] - P[k]));
    printf("    fit of a patch of its own space: control points within %.3e, samples within %.3e\n", dp, e);
    assert_true(dp < 1e-12 && e >= 0 && e < 1e-13);
    cs_surface_destroy(&g);
    f.ncontrol[0] = 24;
    assert_null(cs_surface_fit(&f, NULL, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    printf("    refused: %s\n", err.message);
    cs_surface_destroy(&s);

    cs_surface_shape_def sd = cs_surface_shape_def_default(CS_SURFACE_DOME);
    sd.height = 0.4;
    s = cs_surface_shape(&sd, &e, &err);
    double worst = 0, R = (0.5 + 0.16) / 0.8;
    for (int k = 0; k < 400; ++k) {
        double x[3];
        cs_surface_position(s, cs_test_uniform(&rng, 0, 1), cs_test_uniform(&rng, 0, 1), x);
        worst = fmax(worst, fabs(sqrt(x[0] * x[0] + x[1] * x[1] + (x[2] - (0.4 - R)) * (x[2] - (0.4 - R))) - R));
    }
    double apex[3];
    cs_surface_position(s, 0.5, 0.5, apex);
    printf("    dome (12 x 12 bicubic): sample error %.3e m, distance to the sphere %.3e m, apex %.6f m\n", e, worst, apex[2]);
    assert_true(e < 1e-4 && worst < 5e-5 && fabs(apex[2] - 0.4) < 1e-5);
    cs_surface_destroy(&s);
}

/* The other shapes build, with parameters in range; out-of-range parameters are refused by name. */
static void surface_shapes_and_their_parameters(void **state)
{
    (void)state;
    cs_error err;
    cs_surface_kind kind;
    assert_true(cs_surface_kind_from_name("bumps", &kind) && kind == CS_SURFACE_BUMPS);
    assert_false(cs_surface_kind_from_name("tower", &kind));
    assert_string_equal(cs_surface_kind_name(CS_SURFACE_VAULT), "vault");
    cs_surface_shape_def d = cs_surface_shape_def_default(CS_SURFACE_BUMPS);
    d.size = 2, d.height = 0.25, d.bumps = 3;
    double e = -1, x[3];
    cs_surface *s = cs_surface_shape(&d, &e, &err);
    assert_non_null(s);
    cs_surface_position(s, 0.5, 0.5, x); /* the middle bump's top */
    printf("    bumps: fit error %.3e m, middle bump top z %.6f\n", e, x[2]);
    assert_true(e > 0 && e < 0.01 && fabs(x[2] - 0.25) < 0.01);
    cs_surface_destroy(&s);
    static const struct {
        cs_surface_kind kind;
        double size, height;
        int64_t bumps, cp;
        const char *message;
    } bad[] = {
        {CS_SURFACE_DOME, 1, 0.8, 2, 12, "dome: height 0.8 is above the half diagonal 0.707107 of the plan (a hemisphere)"},
        {CS_SURFACE_VAULT, 1, 0.6, 2, 12, "vault: height 0.6 is above half the span 0.5 (a half circle)"},
        {CS_SURFACE_SADDLE, -1, 0.2, 2, 12, "saddle: size -1 is outside (0, 1e6] m"},
        {CS_SURFACE_SADDLE, 1, 0, 2, 12, "saddle: height 0 is outside (0, 1e6] m"},
        {CS_SURFACE_BUMPS, 1, 0.2, 17, 12, "bumps: bumps 17 is outside 1..16"},
        {CS_SURFACE_DOME, 1, 0.2, 2, 3, "dome: control points 3 is outside 4..200"},
        {CS_SURFACE_DOME, 1, 0.2, 2, 100, "dome: samples 64 is outside 100..2000 (at least the control points)"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        d = cs_surface_shape_def_default(bad[k].kind);
        d.size = bad[k].size, d.height = bad[k].height, d.bumps = bad[k].bumps, d.control_points = bad[k].cp;
        assert_null(cs_surface_shape(&d, NULL, &err));
        assert_int_equal(err.status, CS_ERR_INVALID);
        assert_string_equal(err.message, bad[k].message);
    }
}

/* Every refused definition with its message. */
static void surface_definitions_are_checked(void **state)
{
    (void)state;
    double t4[8] = {0, 0, 0, 0, 1, 1, 1, 1}, P[48], W[16];
    for (int k = 0; k < 48; ++k) P[k] = k * 0.1;
    for (int k = 0; k < 16; ++k) W[k] = 1;
    cs_error err;
    cs_surface_def d;
#define RESET() (d = cs_surface_def_default(), d.ncontrol[0] = d.ncontrol[1] = 4, d.knots[0] = d.knots[1] = t4, \
                 d.points = P, d.weights = W)
    RESET();
    cs_surface *s = cs_surface_create(&d, &err);
    assert_non_null(s);
    assert_int_equal(cs_surface_degree(s, 1), 3);
    assert_int_equal(cs_surface_ncontrol(s, 0), 4);
    assert_non_null(cs_surface_weights(s));
    cs_surface_destroy(&s);
    cs_surface_destroy(&s); /* a pointer to NULL */
    static const char *const msg[] = {
        "surface: degree_u: 0 is outside 1..9",
        "surface: control_points: 4 control points along v: needs 5..10000 for degree 4",
        "surface: knots_u[5]: 0.5 is below the knot before it (1)",
        "surface: knots_v[3]: is 0.5, but the domain must start at 0 (knot p = 3)",
        "surface: knots_u[4]: is 0.75, but the domain must end at 1 (knot n = 4, the number of control points)",
        "surface: knots_u: missing",
        "surface: control point (2, 1): coordinate inf is not finite or beyond 1e150",
        "surface: weight (3, 3): 0 is outside [1e-100, 1e100]",
        "surface: knots_u[7]: 0.5 appears 4 times, more than the degree (3) allows for an interior knot",
    };
    double bad_t[8], inner[10] = {0, 0, 0, 0, 0.5, 0.5, 0.5, 0.5, 1, 1};
    double Pb[3 * 24];
    for (int c = 0; c < 9; ++c) {
        RESET();
        memcpy(bad_t, t4, sizeof bad_t);
        switch (c) {
        case 0: d.degree[0] = 0; break;
        case 1: d.degree[1] = 4; break;
        case 2: bad_t[5] = 0.5, d.knots[0] = bad_t; break;
        case 3: bad_t[3] = 0.5, d.knots[1] = bad_t; break;
        case 4: bad_t[4] = 0.75, d.knots[0] = bad_t; break;
        case 5: d.knots[0] = NULL; break;
        case 6: memcpy(Pb, P, sizeof P), Pb[3 * 6 + 1] = INFINITY, d.points = Pb; break;
        case 7: W[15] = 0; break;
        case 8: d.ncontrol[0] = 6, d.knots[0] = inner, memcpy(Pb, P, sizeof P), memcpy(Pb + 48, P, 24 * sizeof(double)),
                d.points = Pb, d.weights = NULL; break;
        }
        assert_null(cs_surface_create(&d, &err));
        assert_int_equal(err.status, CS_ERR_INVALID);
        assert_string_equal(err.message, msg[c]);
        W[15] = 1;
    }
#undef RESET
    assert_null(cs_surface_create(NULL, &err));
}

/* Creation, mesh and fit report out of memory and leak nothing; evaluation allocates nothing. */
static void surface_allocation(void **state)
{
    (void)state;
    cs_surface_shape_def d = cs_surface_shape_def_default(CS_SURFACE_DOME);
    d.control_points = 5, d.samples = 9;
    cs_error err;
    for (int which = 0; which < 2; ++which) {
        cs_alloc_stats s0 = cs_alloc_stats_get();
        test_alloc_install();
        test_alloc_fail_at(0);
        cs_surface *s = cs_surface_shape(&d, NULL, &err);
        cs_trimesh *m = which ? cs_surface_mesh(s, 3, 2, &err) : NULL;
        long n = test_alloc_calls();
        cs_trimesh_destroy(&m);
        cs_surface_destroy(&s);
        for (long k = 1; k <= n; ++k) {
            test_alloc_fail_at(k);
            s = cs_surface_shape(&d, NULL, &err);
            m = which && s ? cs_surface_mesh(s, 3, 2, &err) : NULL;
            bool ok = which ? m != NULL : s != NULL;
            if (ok) fail_msg("allocation %ld of %ld failed, but the call succeeded", k, n);
            assert_int_equal(err.status, CS_ERR_NOMEM);
            cs_trimesh_destroy(&m);
            cs_surface_destroy(&s);
            assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
        }
        test_alloc_uninstall();
        printf("    %s: %ld allocations, each failure reported\n", which ? "shape + mesh" : "fitted shape", n);
    }
    cs_surface *s = cs_surface_shape(&d, NULL, &err);
    cs_alloc_stats a = cs_alloc_stats_get();
    cs_surface_point x;
    for (int k = 0; k < 100; ++k) cs_surface_eval(s, k / 99.0, 1 - k / 99.0, &x);
    (void)cs_surface_area(s);
    assert_int_equal(cs_alloc_stats_get().calls, a.calls);
    cs_surface_destroy(&s);
}

int test_surface_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(surface_derivatives_match_finite_differences),
        cmocka_unit_test(surface_values_follow_the_bernstein_form),
        cmocka_unit_test(surface_exact_shapes_and_areas),
        cmocka_unit_test(surface_mesh_samples_the_patch),
        cmocka_unit_test(surface_fit_reproduces_and_approximates),
        cmocka_unit_test(surface_shapes_and_their_parameters),
        cmocka_unit_test(surface_definitions_are_checked),
        cmocka_unit_test(surface_allocation),
    };
    return cmocka_run_group_tests_name("surface", tests, NULL, NULL);
}
