/* Tests of beam cross-sections: exact area moments, the mesh, the P2 warping
 * function and torsion constant against classical closed forms, boundary stresses
 * and input validation. References: S. Timoshenko & J. N. Goodier, Theory of
 * Elasticity (2nd ed., McGraw-Hill 1951), §105 (elliptic cross-section) and §109
 * (rectangular cross-section). */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/section.h"
#include "section/mesh2d.h"
#include "section/warping.h"

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

static cs_section *make(const cs_section_def *d)
{
    cs_error err;
    cs_error_clear(&err);
    cs_section *s = cs_section_create(d, &err);
    if (!s) fail_msg("cs_section_create: %s (%s)", err.message, cs_status_name(err.status));
    return s;
}

static cs_section_def rectangle(double w, double h)
{
    cs_section_def d = cs_section_def_default();
    d.width = w;
    d.height = h;
    return d;
}

static cs_section_def ellipse(double w, double h)
{
    cs_section_def d = rectangle(w, h);
    d.kind = CS_SECTION_ELLIPSE;
    return d;
}

static cs_section_def polygon(int n, const double *xy)
{
    cs_section_def d = cs_section_def_default();
    d.kind = CS_SECTION_POLYGON;
    d.polygon_count = n;
    d.polygon = xy;
    return d;
}

/* Five-pointed star, outer radius 1 and inner radius 0.45, shifted off the origin. */
static void star(double xy[20])
{
    for (int i = 0; i < 10; ++i) {
        double t = CS_PI / 2 + CS_PI * i / 5, r = i % 2 ? 0.45 : 1.0;
        xy[2 * i] = 0.3 + r * cos(t);
        xy[2 * i + 1] = -0.2 + r * sin(t);
    }
}

/* Torsion constant of an a x b rectangle, a >= b (Timoshenko & Goodier §109):
 * J = a b³ [1/3 - (64/π⁵)(b/a) Σ_{n odd} tanh(nπa/2b)/n⁵]. */
static double rectangle_J(double w, double h)
{
    double a = fmax(w, h), b = fmin(w, h), sum = 0.0;
    for (int n = 1; n < 1000; n += 2) sum += tanh(n * CS_PI * a / (2 * b)) / pow(n, 5);
    return a * b * b * b * (1.0 / 3.0 - 64.0 / pow(CS_PI, 5) * (b / a) * sum);
}

/* Torsion constant of an ellipse with semi-axes a, b: πa³b³/(a² + b²) (T&G §105). */
static double ellipse_J(double a, double b) { return CS_PI * a * a * a * b * b * b / (a * a + b * b); }

/* ---- exact area moments -------------------------------------------------------------- */

static void section_rectangle_moments_are_exact(void **state)
{
    (void)state;
    double w = 0.01, h = 0.002;
    cs_section_def d = rectangle(w, h);
    cs_section *s = make(&d);
    const cs_section_props *p = cs_section_properties(s);
    CS_CHECK_REL("rectangle area w h", rel(p->area, w * h), 1e-15);
    CS_CHECK_REL("rectangle I_uu = h w^3/12", rel(p->I_uu, h * w * w * w / 12), 1e-15);
    CS_CHECK_REL("rectangle I_vv = w h^3/12", rel(p->I_vv, w * h * h * h / 12), 1e-15);
    CS_CHECK_REL("rectangle max_radius (half diagonal)", rel(p->max_radius, hypot(w, h) / 2), 1e-15);
    assert_true(p->I_uv == 0 && p->centroid[0] == 0 && p->centroid[1] == 0);
    /* the same outline through Green's theorem, away from the origin */
    const double xy[8] = {1, 2, 1 + w, 2, 1 + w, 2 + h, 1, 2 + h};
    cs_section_def dp = polygon(4, xy);
    cs_section *q = make(&dp);
    const cs_section_props *pq = cs_section_properties(q);
    CS_CHECK_REL("rectangle vs polygon: area", rel(pq->area, p->area), 1e-12);
    CS_CHECK_REL("rectangle vs polygon: I_uu", rel(pq->I_uu, p->I_uu), 1e-10);
    CS_CHECK_REL("rectangle vs polygon: I_vv", rel(pq->I_vv, p->I_vv), 1e-10);
    CS_CHECK_REL("rectangle vs polygon: centroid", rel(hypot(pq->centroid[0], pq->centroid[1]), hypot(1 + w / 2, 2 + h / 2)), 1e-14);
    assert_true(fabs(pq->I_uv) <= 1e-10 * p->I_vv);
    CS_CHECK_REL("rectangle vs polygon: J (same mesh)", rel(pq->J, p->J), 1e-10);
    cs_section_destroy(&s);
    cs_section_destroy(&q);
    assert_null(s);
}

static void section_ellipse_moments_are_exact(void **state)
{
    (void)state;
    double a = 0.004, b = 0.0015;
    cs_section_def d = ellipse(2 * a, 2 * b);
    cs_section *s = make(&d);
    const cs_section_props *p = cs_section_properties(s);
    CS_CHECK_REL("ellipse area pi a b", rel(p->area, CS_PI * a * b), 1e-15);
    CS_CHECK_REL("ellipse I_uu = pi a^3 b/4", rel(p->I_uu, CS_PI * a * a * a * b / 4), 1e-15);
    CS_CHECK_REL("ellipse I_vv = pi a b^3/4", rel(p->I_vv, CS_PI * a * b * b * b / 4), 1e-15);
    CS_CHECK_REL("ellipse max_radius = a", rel(p->max_radius, a), 1e-15);
    /* Independent check: an inscribed N-gon (Green's theorem) converges to the closed
     * forms as O(N^-2): the area ratio is 1 - (2π/N)²/6 + ..., 4.1e-7 for N = 4000, and the
     * second moments' twice that. */
    enum { N = 4000 };
    double *xy = cs_malloc(2 * N * sizeof *xy);
    for (int k = 0; k < N; ++k) {
        xy[2 * k] = a * cos(2 * CS_PI * k / N);
        xy[2 * k + 1] = b * sin(2 * CS_PI * k / N);
    }
    cs_section_def dp = polygon(N, xy);
    dp.mesh_size = 1.0;
    cs_section *q = make(&dp);
    const cs_section_props *pq = cs_section_properties(q);
    double e2 = (2 * CS_PI / N) * (2 * CS_PI / N) / 6;
    CS_CHECK_REL("ellipse vs inscribed 4000-gon: area", rel(pq->area, p->area), 1.05 * e2);
    CS_CHECK_REL("ellipse vs inscribed 4000-gon: I_uu", rel(pq->I_uu, p->I_uu), 2.1 * e2);
    CS_CHECK_REL("ellipse vs inscribed 4000-gon: I_vv", rel(pq->I_vv, p->I_vv), 2.1 * e2);
    cs_free(xy);
    cs_section_destroy(&s);
    cs_section_destroy(&q);
}

/* L of outer box w x h and leg thickness t, corner at (-w/2, -h/2), as its six vertices. */
static void l_vertices(double w, double h, double t, double xy[12])
{
    double x0 = -w / 2, y0 = -h / 2;
    const double v[12] = {x0, y0, x0 + w, y0, x0 + w, y0 + t, x0 + t, y0 + t, x0 + t, y0 + h, x0, y0 + h};
    memcpy(xy, v, sizeof v);
}

static void section_l_shape_matches_polygon_and_composite(void **state)
{
    (void)state;
    double w = 0.012, h = 0.008, t = 0.002;
    cs_section_def d = cs_section_def_default();
    d.kind = CS_SECTION_L;
    d.width = w;
    d.height = h;
    d.thickness = t;
    cs_section *s = make(&d);
    const cs_section_props *p = cs_section_properties(s);
    /* Composite of the bottom leg (w x t) and the upper part of the vertical leg
     * (t x (h - t)), parallel-axis theorem, box centred on the origin. */
    double A1 = w * t, c1[2] = {0, -h / 2 + t / 2}, A2 = t * (h - t), c2[2] = {-w / 2 + t / 2, -h / 2 + t + (h - t) / 2};
    double A = A1 + A2, c[2] = {(A1 * c1[0] + A2 * c2[0]) / A, (A1 * c1[1] + A2 * c2[1]) / A};
    double Iuu = t * w * w * w / 12 + A1 * (c1[0] - c[0]) * (c1[0] - c[0]) + (h - t) * t * t * t / 12 +
                 A2 * (c2[0] - c[0]) * (c2[0] - c[0]);
    double Ivv = w * t * t * t / 12 + A1 * (c1[1] - c[1]) * (c1[1] - c[1]) + t * (h - t) * (h - t) * (h - t) / 12 +
                 A2 * (c2[1] - c[1]) * (c2[1] - c[1]);
    double Iuv = A1 * (c1[0] - c[0]) * (c1[1] - c[1]) + A2 * (c2[0] - c[0]) * (c2[1] - c[1]);
    CS_CHECK_REL("L vs composite: area", rel(p->area, A), 1e-14);
    CS_CHECK_REL("L vs composite: centroid u", rel(p->centroid[0], c[0]), 1e-12);
    CS_CHECK_REL("L vs composite: centroid v", rel(p->centroid[1], c[1]), 1e-12);
    CS_CHECK_REL("L vs composite: I_uu", rel(p->I_uu, Iuu), 1e-12);
    CS_CHECK_REL("L vs composite: I_uv", rel(p->I_uv, Iuv), 1e-12);
    CS_CHECK_REL("L vs composite: I_vv", rel(p->I_vv, Ivv), 1e-12);
    /* The polygon kind with the same vertices and the same element size builds the same mesh. */
    double xy[12];
    l_vertices(w, h, t, xy);
    cs_section_def dp = polygon(6, xy);
    dp.mesh_size = d.mesh_size * t / fmin(w, h);
    cs_section *q = make(&dp);
    const cs_section_props *pq = cs_section_properties(q);
    CS_CHECK_REL("L vs polygon: area", rel(pq->area, p->area), 1e-15);
    CS_CHECK_REL("L vs polygon: I_uv", rel(pq->I_uv, p->I_uv), 1e-15);
    CS_CHECK_REL("L vs polygon: J", rel(pq->J, p->J), 1e-12);
    assert_true(p->J > 0 && p->J < p->polar);
    cs_section_destroy(&s);
    cs_section_destroy(&q);
    /* A thin L (legs 20 t long) against the thin-walled estimate: the legs' centreline
     * length w + h - t times t³/3, less 0.105 t⁴ for each free end (the leading term of
     * the series, J = (b t³/3)(1 - 0.630 t/b), T&G §109). The corner adds a little that
     * the estimate ignores (measured +0.57%), hence 1%. */
    d.width = d.height = 0.02;
    d.thickness = t = 0.001;
    s = make(&d);
    double thin = (2 * d.width - t) * t * t * t / 3 - 2 * 0.105 * t * t * t * t;
    CS_CHECK_REL("thin L J vs thin-walled estimate", rel(cs_section_properties(s)->J, thin), 1e-2);
    /* self-convergence: doubling mesh_size changes J by 2e-4 (singular inner corner) */
    d.mesh_size = 0.2;
    q = make(&d);
    CS_CHECK_REL("thin L J at mesh_size 0.1 vs 0.2", rel(cs_section_properties(s)->J, cs_section_properties(q)->J), 5e-4);
    cs_section_destroy(&s);
    cs_section_destroy(&q);
}

/* Rotate by angle th and translate by (tx, ty). */
static void transform(int n, const double *in, double th, double tx, double ty, double *out)
{
    for (int i = 0; i < n; ++i) {
        double x = in[2 * i], y = in[2 * i + 1];
        out[2 * i] = cos(th) * x - sin(th) * y + tx;
        out[2 * i + 1] = sin(th) * x + cos(th) * y + ty;
    }
}

/* Smaller side of the bounding box of n points. */
static double min_box_side(int n, const double *xy)
{
    double lo[2], hi[2];
    csi_mesh2d_polygon_box(n, xy, lo, hi);
    return fmin(hi[0] - lo[0], hi[1] - lo[1]);
}

/* Rotating and translating a polygon moves the centroid with it, keeps area and J, and
 * turns the second-moment tensor into R I Rᵀ; reversing its orientation changes nothing. */
static void check_invariance(int n, const double *xy, double J_tol, const char *label)
{
    double *moved = cs_malloc((size_t)(4 * n) * sizeof *moved), *reversed = moved + 2 * n;
    double th = 0.7, tx = 3.0, ty = -2.0, C = cos(th), S = sin(th);
    transform(n, xy, th, tx, ty, moved);
    for (int i = 0; i < n; ++i) memcpy(reversed + 2 * i, xy + 2 * (n - 1 - i), 2 * sizeof(double));
    cs_section_def d0 = polygon(n, xy), d1 = polygon(n, moved), d2 = polygon(n, reversed);
    d1.mesh_size *= min_box_side(n, xy) / min_box_side(n, moved); /* the same element size */
    cs_section *s0 = make(&d0), *s1 = make(&d1), *s2 = make(&d2);
    const cs_section_props *p0 = cs_section_properties(s0), *p1 = cs_section_properties(s1),
                           *p2 = cs_section_properties(s2);
    char line[96];
    snprintf(line, sizeof line, "moved %s: area", label);
    CS_CHECK_REL(line, rel(p1->area, p0->area), 1e-13);
    double c[2] = {C * p0->centroid[0] - S * p0->centroid[1] + tx, S * p0->centroid[0] + C * p0->centroid[1] + ty};
    snprintf(line, sizeof line, "moved %s: centroid", label);
    CS_CHECK_REL(line, cs_test_rel_err(p1->centroid, c, 2, 1.0), 1e-13);
    double I[3] = {C * C * p0->I_uu - 2 * C * S * p0->I_uv + S * S * p0->I_vv,
                   C * S * (p0->I_uu - p0->I_vv) + (C * C - S * S) * p0->I_uv,
                   S * S * p0->I_uu + 2 * C * S * p0->I_uv + C * C * p0->I_vv};
    double got[3] = {p1->I_uu, p1->I_uv, p1->I_vv};
    snprintf(line, sizeof line, "moved %s: moments R I R^T", label);
    CS_CHECK_REL(line, cs_test_rel_err(got, I, 3, 0.0), 1e-12);
    /* different meshes (the lattice is not rotated): agreement within discretization */
    snprintf(line, sizeof line, "moved %s: J", label);
    CS_CHECK_REL(line, rel(p1->J, p0->J), J_tol);
    snprintf(line, sizeof line, "clockwise %s: area, J (same mesh)", label);
    CS_CHECK_REL(line, fmax(rel(p2->area, p0->area), rel(p2->J, p0->J)), 1e-12);
    cs_section_destroy(&s0);
    cs_section_destroy(&s1);
    cs_section_destroy(&s2);
    cs_free(moved);
}

static void section_polygon_is_rotation_and_translation_invariant(void **state)
{
    (void)state;
    /* convex: J agrees within the discretization error (measured 5.6e-5) */
    const double pentagon[10] = {0, 0, 2.0, -0.3, 2.6, 1.1, 1.2, 2.0, -0.4, 1.0};
    check_invariance(5, pentagon, 3e-4, "pentagon");
    /* the star's inner corners are singular (J converges as h^1.4): 2e-3 */
    double st[20];
    star(st);
    check_invariance(10, st, 2e-3, "star");
}

/* ---- mesh validity ---------------------------------------------------------------------- */

/* Sum of the lengths of mesh edges used by one triangle only that lie on [a, b] (all of
 * them when a is NULL). */
static double free_length_on(const double *xy, const int64_t *keys, int m, int64_t nv, const double *a,
                             const double *b, double tol)
{
    double len = 0.0;
    for (int i = 0; i < m;) {
        int j = i;
        while (j < m && keys[j] == keys[i]) ++j;
        const double *p = xy + 2 * (keys[i] / nv), *q = xy + 2 * (keys[i] % nv);
        if (j - i == 1 && (!a || (csi_mesh2d_segment_distance(a, b, p) <= tol && csi_mesh2d_segment_distance(a, b, q) <= tol)))
            len += hypot(q[0] - p[0], q[1] - p[1]);
        i = j;
    }
    return len;
}

/* Independent mesh check against the outline poly (centroidal coordinates): triangles
 * counter-clockwise, areas summing to the outline's, no edge in more than two
 * triangles, and every outline edge exactly covered by free mesh edges. */
static void check_mesh(const cs_section *s, int n, const double *poly, const char *label)
{
    const double *xy;
    const int *tri;
    int nt = cs_section_mesh(s, &xy, &tri), nv = 0;
    for (int i = 0; i < 3 * nt; ++i) nv = tri[i] + 1 > nv ? tri[i] + 1 : nv;
    double sum = 0.0, size = 0.0;
    for (int t = 0; t < nt; ++t) {
        double a2 = csi_mesh2d_orient2d(xy + 2 * tri[3 * t], xy + 2 * tri[3 * t + 1], xy + 2 * tri[3 * t + 2]);
        if (!(a2 > 0)) fail_msg("%s: triangle %d not counter-clockwise", label, t);
        sum += a2 / 2;
    }
    for (int i = 0; i < 2 * n; ++i) size = fmax(size, fabs(poly[i]));
    char line[128];
    snprintf(line, sizeof line, "%s mesh: area sum (%d triangles)", label, nt);
    CS_CHECK_REL(line, rel(sum, fabs(csi_mesh2d_polygon_area(n, poly))), 1e-12);
    int64_t *keys = csi_mesh2d_edge_keys(nv, nt, tri);
    for (int i = 0; i + 2 < 3 * nt; ++i)
        if (keys[i] == keys[i + 2]) fail_msg("%s: edge in three triangles", label);
    double worst = 0.0, perimeter = 0.0;
    for (int i = 0; i < n; ++i) {
        const double *a = poly + 2 * i, *b = poly + 2 * ((i + 1) % n);
        double len = free_length_on(xy, keys, 3 * nt, nv, a, b, 1e-12 * size);
        perimeter += hypot(b[0] - a[0], b[1] - a[1]);
        worst = fmax(worst, rel(len, hypot(b[0] - a[0], b[1] - a[1])));
    }
    snprintf(line, sizeof line, "%s mesh: outline edges covered", label);
    CS_CHECK_REL(line, worst, 1e-12);
    snprintf(line, sizeof line, "%s mesh: free edges = perimeter", label);
    CS_CHECK_REL(line, rel(free_length_on(xy, keys, 3 * nt, nv, NULL, NULL, 0.0), perimeter), 1e-12);
    cs_free(keys);
}

/* Outline vertices shifted to the centroid. */
static void centre(int n, const double *in, const double c[2], double *out)
{
    for (int i = 0; i < n; ++i) {
        out[2 * i] = in[2 * i] - c[0];
        out[2 * i + 1] = in[2 * i + 1] - c[1];
    }
}

static void section_meshes_are_valid(void **state)
{
    (void)state;
    cs_section_def dr = rectangle(0.01, 0.002);
    cs_section *s = make(&dr);
    const double r[8] = {-0.005, -0.001, 0.005, -0.001, 0.005, 0.001, -0.005, 0.001};
    check_mesh(s, 4, r, "rectangle");
    cs_section_destroy(&s);

    /* the ellipse is meshed on the equal-area polygon documented in section.h */
    cs_section_def de = ellipse(0.006, 0.002);
    s = make(&de);
    int N = de.ellipse_segments;
    double *el = cs_malloc((size_t)(2 * N) * sizeof *el), f = sqrt(2 * CS_PI / (N * sin(2 * CS_PI / N)));
    for (int k = 0; k < N; ++k) {
        el[2 * k] = f * 0.003 * cos(2 * CS_PI * k / N);
        el[2 * k + 1] = f * 0.001 * sin(2 * CS_PI * k / N);
    }
    check_mesh(s, N, el, "ellipse");
    CS_CHECK_REL("ellipse polygon area = pi a b", rel(fabs(csi_mesh2d_polygon_area(N, el)), cs_section_properties(s)->area), 1e-14);
    cs_free(el);
    cs_section_destroy(&s);

    double l[12], lc[12];
    cs_section_def dl = cs_section_def_default();
    dl.kind = CS_SECTION_L;
    dl.width = 0.01, dl.height = 0.006, dl.thickness = 0.001;
    s = make(&dl);
    l_vertices(dl.width, dl.height, dl.thickness, l);
    centre(6, l, cs_section_properties(s)->centroid, lc);
    check_mesh(s, 6, lc, "L");
    cs_section_destroy(&s);

    double st[20], stc[20];
    star(st);
    for (double ms = 0.05; ms <= 1.0; ms *= 4) {
        cs_section_def ds = polygon(10, st);
        ds.mesh_size = ms;
        s = make(&ds);
        centre(10, st, cs_section_properties(s)->centroid, stc);
        check_mesh(s, 10, stc, ms < 0.1 ? "star (fine)" : ms < 0.5 ? "star" : "star (coarse)");
        cs_section_destroy(&s);
    }

    /* a narrow slot (0.2 wide with h = 0.3) forces missing boundary segments to be split */
    const double slot[16] = {0, 0, 4, 0, 4, 3, 3, 3, 3, 0.2, 2.8, 0.2, 2.8, 3, 0, 3};
    double slotc[16];
    cs_section_def dsl = polygon(8, slot);
    s = make(&dsl);
    centre(8, slot, cs_section_properties(s)->centroid, slotc);
    check_mesh(s, 8, slotc, "slotted");
    cs_section_destroy(&s);
}

/* ---- torsion constant ------------------------------------------------------------------- */

static void section_rectangle_J_matches_series(void **state)
{
    (void)state;
    /* P2 at the default mesh_size 0.1 measures 1.2e-4 (square), 3.8e-5 (2:1), 1.3e-5 (5:1) and
     * 5.5e-6 (10:1): about 3 times that per aspect */
    const double aspects[4] = {1, 2, 5, 10}, tol[4] = {3e-4, 1e-4, 4e-5, 2e-5};
    for (int k = 0; k < 4; ++k) {
        for (int swap = 0; swap < 2; ++swap) {
            double w = swap ? 0.002 : 0.002 * aspects[k], h = swap ? 0.002 * aspects[k] : 0.002;
            cs_section_def d = rectangle(w, h);
            cs_section *s = make(&d);
            char label[96];
            snprintf(label, sizeof label, "rectangle %gx%g J vs T&G §109 series", w / 0.002, h / 0.002);
            CS_CHECK_REL(label, rel(cs_section_properties(s)->J, rectangle_J(w, h)), tol[k]);
            cs_section_destroy(&s);
        }
    }
}

static void section_rectangle_J_converges_as_h4(void **state)
{
    (void)state;
    double e_prev = 0.0;
    for (double ms = 0.2; ms > 0.04; ms /= 2) {
        cs_section_def d = rectangle(2.0, 1.0);
        d.mesh_size = ms;
        cs_section *s = make(&d);
        double e = rel(cs_section_properties(s)->J, rectangle_J(2.0, 1.0));
        int nodes, tris;
        cs_section_mesh_size(s, &nodes, &tris);
        printf("    2:1 rectangle, mesh_size %.3f: %5d P2 nodes, J rel. error %.3e", ms, nodes, e);
        if (e_prev > 0) {
            /* P2 energy error O(h⁴): halving h divides it by ~16; demand at least 4 */
            printf(", reduction factor %.1f (min 4)", e_prev / e);
            assert_true(e_prev / e >= 4.0);
        }
        printf("\n");
        e_prev = e;
        cs_section_destroy(&s);
    }
}

static void section_ellipse_J_matches_closed_form(void **state)
{
    (void)state;
    const double axes[3][2] = {{2.0, 1.0}, {5.0, 1.0}, {1.0, 3.0}};
    for (int k = 0; k < 3; ++k) {
        double a = axes[k][0], b = axes[k][1];
        cs_section_def d = ellipse(2 * a, 2 * b);
        cs_section *s = make(&d);
        char label[96];
        snprintf(label, sizeof label, "ellipse a=%g b=%g J vs pi a^3 b^3/(a^2+b^2)", a, b);
        /* Meshed on the 96-segment equal-area polygon; J is the mesh's J/polar times the
         * exact polar moment. While the sides stay single P2 edges ψ_h = k u v exactly and J
         * matches to 1e-15; the 5:1 ellipse's sides are split and the FEM sees the polygon's
         * corners (measured 1.4e-6). */
        CS_CHECK_REL(label, rel(cs_section_properties(s)->J, ellipse_J(a, b)), k == 1 ? 5e-6 : 1e-13);
        cs_section_destroy(&s);
    }
}

/* Largest |ψ| (on and just inside the boundary) and |∇ψ| (boundary samples) of a section. */
static void warping_extent(const cs_section *s, double *psi_max, double *grad_max)
{
    *psi_max = *grad_max = 0.0;
    for (int k = 0; k < cs_section_boundary_count(s); ++k) {
        double uv[2], g[2], in[2];
        cs_section_boundary_sample(s, k, uv, g);
        *grad_max = fmax(*grad_max, hypot(g[0], g[1]));
        in[0] = 0.97 * uv[0], in[1] = 0.97 * uv[1];
        *psi_max = fmax(*psi_max, fmax(fabs(cs_section_warping(s, uv)), fabs(cs_section_warping(s, in))));
    }
}

static void section_circle_has_no_warping(void **state)
{
    (void)state;
    double r = 0.003, psi_max, grad_max;
    /* Default mesh: the 96-gon's sides are shorter than h and stay single P2 edges; the
     * load (v, -u)·n = ±s (s along the side) then cancels at every vertex, so ψ_h = 0. */
    cs_section_def d = ellipse(2 * r, 2 * r);
    cs_section *s = make(&d);
    const cs_section_props *p = cs_section_properties(s);
    CS_CHECK_REL("circle (default mesh) J vs polar pi r^4/2", rel(p->J, CS_PI * r * r * r * r / 2), 1e-13);
    warping_extent(s, &psi_max, &grad_max);
    CS_CHECK_REL("circle (default mesh) max |psi| / r^2", psi_max / (r * r), 1e-12);
    CS_CHECK_REL("circle (default mesh) max |grad psi| / r", grad_max / r, 1e-12);
    cs_section_destroy(&s);
    /* Fine mesh (h < side): the FEM now resolves the 96-gon's own warping, confined to
     * its corners (measured |ψ| 1.8e-4 r², |∇ψ| 2.5e-2 r next to a corner, J 6.6e-6 low). */
    d.mesh_size = 0.02;
    s = make(&d);
    p = cs_section_properties(s);
    CS_CHECK_REL("circle (fine mesh) J vs polar pi r^4/2", rel(p->J, CS_PI * r * r * r * r / 2), 2e-5);
    CS_CHECK_REL("circle (fine mesh) J vs its polar moment", rel(p->J, p->polar), 2e-5);
    assert_true(p->J <= p->polar);
    warping_extent(s, &psi_max, &grad_max);
    CS_CHECK_REL("circle (fine mesh) max |psi| / r^2", psi_max / (r * r), 5e-4);
    CS_CHECK_REL("circle (fine mesh) max |grad psi| / r", grad_max / r, 5e-2);
    cs_section_destroy(&s);
}

/* The discrete J two ways (Galerkin orthogonality makes ∫ r⊥·∇ψ = -∫|∇ψ|²) and the
 * zero mean of ψ, on the internal modules directly. */
static void section_warping_energy_identity_and_zero_mean(void **state)
{
    (void)state;
    double st[20];
    star(st);
    csi_mesh2d m;
    csi_warping w;
    cs_error err;
    assert_int_equal(csi_mesh2d_build(10, st, 0.1, &m, &err), CS_OK);
    assert_int_equal(csi_warping_solve(&m, &w, &err), CS_OK);
    CS_CHECK_REL("J direct vs polar - int |grad psi|^2", rel(w.J_energy, w.J), 1e-11);
    CS_CHECK_REL("mesh area vs polygon area", rel(w.area, csi_mesh2d_polygon_area(10, st)), 1e-13);
    double integral = 0.0, scale = 0.0;
    for (int t = 0; t < w.nt; ++t) {
        const int *n = w.tri6 + 6 * t;
        double A = csi_mesh2d_orient2d(w.xy + 2 * n[0], w.xy + 2 * n[1], w.xy + 2 * n[2]) / 2;
        for (int e = 3; e < 6; ++e) {
            integral += A / 3 * w.psi[n[e]];
            scale += A / 3 * fabs(w.psi[n[e]]);
        }
    }
    CS_CHECK_REL("int psi dA / int |psi| dA", fabs(integral) / scale, 1e-12);
    /* the star is not centred at the origin here: J does not depend on it */
    assert_true(w.J > 0 && w.J < w.polar);
    csi_warping_free(&w);
    csi_mesh2d_free(&m);
}

static void section_ellipse_warping_is_exact(void **state)
{
    (void)state;
    double a = 2.0, b = 1.0, k = (b * b - a * a) / (a * a + b * b);
    cs_section_def d = ellipse(2 * a, 2 * b);
    cs_section *s = make(&d);
    /* ψ = -(a² - b²)/(a² + b²) u v solves the ellipse problem (T&G §105) */
    double worst = 0.0;
    for (double u = -1.95; u < 1.96; u += 0.13)
        for (double v = -0.95; v < 0.96; v += 0.07) {
            if (u * u / (a * a) + v * v / (b * b) > 0.99) continue;
            double uv[2] = {u, v};
            worst = fmax(worst, fabs(cs_section_warping(s, uv) - k * u * v));
        }
    CS_CHECK_REL("ellipse psi vs -(a^2-b^2)/(a^2+b^2) u v, scaled by ab", worst / (a * b), 1e-10);
    double outside[2] = {2.5, 0.0};
    assert_true(cs_section_warping(s, outside) == 0.0);
    cs_section_destroy(&s);
}

/* ---- stresses --------------------------------------------------------------------------- */

static void section_ellipse_torsion_shear(void **state)
{
    (void)state;
    double a = 0.004, b = 0.002, G = 8e10, tau = 0.5;
    cs_section_def d = ellipse(2 * a, 2 * b);
    cs_section *s = make(&d);
    cs_section_strain e = {.axial = 0, .kappa = {0, 0}, .twist = tau};
    /* T&G §105: τ_max = 2T/(πab²) with T = G J τ, at the ends of the minor axis */
    double expect = 2 * G * ellipse_J(a, b) * tau / (CS_PI * a * b * b);
    double vm = cs_section_max_von_mises(s, 2e11, G, &e);
    /* the 96-gon's vertex at the minor-axis end lies 3.6e-4 b outside the ellipse */
    CS_CHECK_REL("ellipse torsion max shear 2T/(pi a b^2)", rel(vm / sqrt(3.0), expect), 1e-3);
    double best = 0.0, at[2] = {0, 0};
    for (int k = 0; k < cs_section_boundary_count(s); ++k) {
        double uv[2], g[2];
        cs_section_boundary_sample(s, k, uv, g);
        double sh = G * tau * hypot(g[0] - uv[1], g[1] + uv[0]);
        if (sh > best) best = sh, at[0] = uv[0], at[1] = uv[1];
    }
    assert_true(fabs(at[0]) < 1e-12 * a && rel(fabs(at[1]), b) < 1e-3);
    cs_section_destroy(&s);
}

static void section_rectangle_bending_and_axial_stress(void **state)
{
    (void)state;
    double w = 0.01, h = 0.002, E = 2e11, G = 8e10;
    cs_section_def d = rectangle(w, h);
    cs_section *s = make(&d);
    cs_section_strain axial = {.axial = 1e-3}, bend1 = {.kappa = {0.7, 0}}, bend2 = {.kappa = {0, -0.3}},
                      both = {.axial = -2e-4, .kappa = {0.7, 0}};
    CS_CHECK_REL("axial: sigma = E eps", rel(cs_section_max_von_mises(s, E, G, &axial), E * 1e-3), 1e-14);
    CS_CHECK_REL("bending k1: max sigma = E k c (c = w/2)", rel(cs_section_max_von_mises(s, E, G, &bend1), E * 0.7 * w / 2), 1e-14);
    CS_CHECK_REL("bending k2: max sigma = E k c (c = h/2)", rel(cs_section_max_von_mises(s, E, G, &bend2), E * 0.3 * h / 2), 1e-14);
    CS_CHECK_REL("axial + bending: E (|eps| + k c)", rel(cs_section_max_von_mises(s, E, G, &both), E * (2e-4 + 0.7 * w / 2)), 1e-14);
    assert_int_equal(cs_section_boundary_count(s) % 2, 0);
    cs_section_destroy(&s);
}

/* The maximum alone (no gradient: squared stresses compared, one square root) equals the maximum
 * the gradient's path returns, bit for bit, on random strains mixing axial, bending and torsion. */
static void section_max_value_equals_gradient_path(void **state)
{
    (void)state;
    double E = 2.6e10, G = 1e10;
    cs_section_def d = rectangle(0.01, 0.0015);
    cs_section *s = make(&d);
    cs_test_rng rng = {12345};
    int differ = 0;
    for (int k = 0; k < 2000; ++k) {
        cs_section_strain e = {cs_test_uniform(&rng, -1e-3, 1e-3),
                               {cs_test_uniform(&rng, -2, 2), cs_test_uniform(&rng, -2, 2)},
                               k % 3 == 0 ? 0 : cs_test_uniform(&rng, -3, 3)};
        cs_section_strain g;
        differ += cs_section_max_von_mises(s, E, G, &e) != cs_section_max_von_mises_grad(s, E, G, &e, &g);
    }
    printf("    2000 strains: %d maxima differ\n", differ);
    assert_int_equal(differ, 0);
    cs_section_strain zero = {0, {0, 0}, 0};
    assert_true(cs_section_max_von_mises(s, E, G, &zero) == 0);
    cs_section_destroy(&s);
}

/* ---- input validation ------------------------------------------------------------------- */

/* Creation must fail with CS_ERR_INVALID and a message containing `what`. */
static void expect_invalid(const cs_section_def *d, const char *what)
{
    cs_error err;
    cs_error_clear(&err);
    cs_section *s = cs_section_create(d, &err);
    if (s || err.status != CS_ERR_INVALID || !strstr(err.message, what))
        fail_msg("expected invalid '%s', got status %s: '%s'", what, cs_status_name(err.status), err.message);
    printf("    rejected: %s\n", err.message);
}

static void section_bad_definitions_are_rejected(void **state)
{
    (void)state;
    expect_invalid(NULL, "def");
    cs_section_def d = rectangle(0.01, 0.002);
    d.kind = (cs_section_kind)9;
    expect_invalid(&d, "kind");
    d = rectangle(NAN, 0.002);
    expect_invalid(&d, "width");
    d = rectangle(0.0, 0.002);
    expect_invalid(&d, "width");
    d = rectangle(0.01, -1.0);
    expect_invalid(&d, "height");
    d = rectangle(1.0, 0.001); /* 1000:1 at the smallest mesh_size: about 1e9 points */
    d.mesh_size = 0.001;
    expect_invalid(&d, "mesh_size");
    d = rectangle(0.01, 0.002);
    d.mesh_size = 0.0;
    expect_invalid(&d, "mesh_size");
    d.mesh_size = INFINITY;
    expect_invalid(&d, "mesh_size");
    d = ellipse(0.01, 0.002);
    d.ellipse_segments = 4;
    expect_invalid(&d, "ellipse_segments");
    d = rectangle(0.01, 0.002);
    d.kind = CS_SECTION_L;
    expect_invalid(&d, "thickness");
    d.thickness = 0.002;
    expect_invalid(&d, "thickness");
    d.thickness = NAN;
    expect_invalid(&d, "thickness");

    const double sq[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    d = polygon(2, sq);
    expect_invalid(&d, "polygon_count");
    double *many = cs_calloc(2 * 10001, sizeof *many); /* over the vertex limit */
    d = polygon(10001, many);
    expect_invalid(&d, "polygon_count");
    cs_free(many);
    d = polygon(4, NULL);
    expect_invalid(&d, "polygon is NULL");
    const double nan_v[8] = {0, 0, 1, 0, NAN, 1, 0, 1};
    d = polygon(4, nan_v);
    expect_invalid(&d, "vertex 2 is not finite");
    const double dup[10] = {0, 0, 1, 0, 1, 0, 1, 1, 0, 1};
    d = polygon(5, dup);
    expect_invalid(&d, "duplicate consecutive");
    const double closed[10] = {0, 0, 1, 0, 1, 1, 0, 1, 0, 0};
    d = polygon(5, closed);
    expect_invalid(&d, "duplicate consecutive");
    const double line[6] = {0, 0, 1, 0, 2, 0};
    d = polygon(3, line);
    expect_invalid(&d, "zero area");
    const double bowtie[8] = {0, 0, 2, 2, 2, 0, 0, 1};
    d = polygon(4, bowtie);
    expect_invalid(&d, "self-intersecting");
    const double spike[10] = {0, 0, 4, 0, 4, 2, 2, 2, 3, 2}; /* last edge folds back on the previous one */
    d = polygon(5, spike);
    expect_invalid(&d, "self-intersecting");
    const double touch[10] = {0, 0, 4, 0, 4, 4, 2, 0.0, 0, 4}; /* vertex 3 on edge 0 */
    d = polygon(5, touch);
    expect_invalid(&d, "self-intersecting");
    cs_section_destroy(NULL);
}

/* ---- cost ---------------------------------------------------------------------------------- */

static void section_default_sections_have_bounded_meshes(void **state)
{
    (void)state;
    double st[20];
    star(st);
    cs_section_def defs[4] = {cs_section_def_default(), ellipse(0.01, 0.002), cs_section_def_default(), polygon(10, st)};
    defs[2].kind = CS_SECTION_L;
    defs[2].thickness = 0.0005;
    const char *names[4] = {"rectangle 10x2 mm", "ellipse 10x2 mm", "L 10x2 mm, t 0.5 mm", "star polygon"};
    for (int k = 0; k < 4; ++k) {
        double t0 = cs_clock_seconds();
        cs_section *s = make(&defs[k]);
        double dt = cs_clock_seconds() - t0;
        int nodes, tris;
        cs_section_mesh_size(s, &nodes, &tris);
        printf("    %-22s %6d P2 nodes %6d triangles  built in %.1f ms\n", names[k], nodes, tris, 1e3 * dt);
        /* the cost is the mesh's size (the time is printed, not tested: make bench measures time);
         * measured 217 .. 10,657 nodes, a mesh refined without bound would have millions */
        assert_true(nodes > 0 && nodes <= 16000);
        cs_section_destroy(&s);
    }
}

/* Sections of any magnitude are computed at unit size (scaled by a power of 2, which changes
 * no rounding): the properties of a section 2^k times larger are exactly 2^(2k) (area) and
 * 2^(4k) (moments, J) times the unit section's, the mesh is the same, and sizes whose area or
 * moments the doubles cannot hold are refused with a message naming the property. */
static void section_magnitudes_scale_exactly_or_are_refused(void **state)
{
    (void)state;
    double st[20];
    star(st);
    const int ks[4] = {-300, -70, 60, 300};
    for (int kind = 0; kind < 4; ++kind) {
        cs_section_def d = kind == 0 ? rectangle(0.02, 0.002) : kind == 1 ? ellipse(0.03, 0.01) : polygon(10, st);
        if (kind == 3) d = (cs_section_def){.kind = CS_SECTION_L, .width = 0.04, .height = 0.03, .thickness = 0.005,
                                            .ellipse_segments = 96, .mesh_size = 0.1};
        cs_section *s0 = make(&d);
        const cs_section_props *p0 = cs_section_properties(s0);
        int nodes0, tris0;
        cs_section_mesh_size(s0, &nodes0, &tris0);
        for (int j = 0; j < 4; ++j) {
            int k = ks[j];
            /* 2^300 m: moments of 2^1200 overflow; 2^-300 m: moments of 2^-1200 underflow */
            bool representable = k > -200 && k < 200;
            cs_section_def dk = d;
            double pk[20];
            dk.width = ldexp(d.width, k), dk.height = ldexp(d.height, k), dk.thickness = ldexp(d.thickness, k);
            for (int c = 0; c < 20; ++c) pk[c] = ldexp(st[c], k);
            if (kind == 2) dk.polygon = pk;
            cs_error err;
            cs_error_clear(&err);
            cs_section *s = cs_section_create(&dk, &err);
            if (!representable) {
                if (s || err.status != CS_ERR_INVALID || !strstr(err.message, k > 0 ? "too large" : "too small"))
                    fail_msg("scale 2^%d: expected a refusal, got '%s'", k, err.message);
                printf("    2^%d: %s\n", k, err.message);
                continue;
            }
            if (!s) fail_msg("scale 2^%d: %s", k, err.message);
            const cs_section_props *p = cs_section_properties(s);
            int nodes, tris;
            cs_section_mesh_size(s, &nodes, &tris);
            assert_int_equal(nodes, nodes0);
            assert_int_equal(tris, tris0);
            assert_true(p->area == ldexp(p0->area, 2 * k));
            assert_true(p->I_uu == ldexp(p0->I_uu, 4 * k) && p->I_vv == ldexp(p0->I_vv, 4 * k));
            assert_true(p->I_uv == ldexp(p0->I_uv, 4 * k));
            assert_true(p->J == ldexp(p0->J, 4 * k) && p->polar == ldexp(p0->polar, 4 * k));
            assert_true(p->max_radius == ldexp(p0->max_radius, k));
            double uv[2] = {0.3 * p0->max_radius, 0.1 * p0->max_radius}, uvk[2] = {ldexp(uv[0], k), ldexp(uv[1], k)};
            assert_true(cs_section_warping(s, uvk) == ldexp(cs_section_warping(s0, uv), 2 * k));
            cs_section_destroy(&s);
        }
        cs_section_destroy(&s0);
    }
    printf("    4 kinds at 2^-70 and 2^60: properties, mesh and warping exactly scaled\n");
}

/* The magnitudes that once crashed the mesher (a heap overflow behind a missing-segment
 * split) or broke its predicates ("segment midpoint is a vertex"), and subnormal sizes: each
 * is refused as invalid input naming what cannot be represented. */
static void section_extreme_rectangles_are_refused(void **state)
{
    (void)state;
    cs_section_def d = rectangle(2e148, 2e147);
    expect_invalid(&d, "I_uu would be about 10^591");
    d = rectangle(1e150, 1e150);
    expect_invalid(&d, "too large");
    d = rectangle(1e-300, 1e-300);
    expect_invalid(&d, "the area would be about 10^-600");
    d = rectangle(5e-324, 5e-324);
    expect_invalid(&d, "too small");
    const double sub[6] = {5e-324, 0, 1e-323, 0, 1e-323, 5e-324};
    d = polygon(3, sub);
    expect_invalid(&d, "too small");
    d = rectangle(1e-5, 1e10);
    expect_invalid(&d, "too slender to mesh");
    /* the largest meshes that are still accepted: below 2e5 points */
    d = rectangle(1.0, 0.004);
    cs_section *s = make(&d);
    cs_section_destroy(&s);
}

/* The mesher meshes at unit size: the 2e148 x 2e147 rectangle (whose meshing once read past
 * the key array of its missing-segment splitting, after the predicates broke down) and tiny
 * ones get exactly the mesh of the same rectangle scaled to unit size. */
static void mesh2d_meshes_any_magnitude_at_unit_size(void **state)
{
    (void)state;
    const double unit[8] = {-0.5, -0.05, 0.5, -0.05, 0.5, 0.05, -0.5, 0.05};
    csi_mesh2d m0;
    cs_error err;
    assert_int_equal(csi_mesh2d_build(4, unit, 0.01, &m0, &err), CS_OK);
    const int ks[3] = {493, -1000, 1020}; /* 2^493: about 2e148; at 2^-1000 (1e-302) squares underflow */
    for (int j = 0; j < 3; ++j) {
        double p[8];
        for (int c = 0; c < 8; ++c) p[c] = ldexp(unit[c], ks[j]);
        csi_mesh2d m;
        cs_error_clear(&err);
        if (csi_mesh2d_build(4, p, ldexp(0.01, ks[j]), &m, &err) != CS_OK) fail_msg("2^%d: %s", ks[j], err.message);
        assert_int_equal(m.nv, m0.nv);
        assert_int_equal(m.nt, m0.nt);
        for (int c = 0; c < 2 * m.nv; ++c) assert_true(m.xy[c] == ldexp(m0.xy[c], ks[j]));
        assert_memory_equal(m.tri, m0.tri, (size_t)(3 * m.nt) * sizeof *m.tri);
        printf("    scale 2^%d: the unit mesh (%d vertices, %d triangles), scaled\n", ks[j], m.nv, m.nt);
        csi_mesh2d_free(&m);
    }
    csi_mesh2d_free(&m0);
}

int test_section_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(section_rectangle_moments_are_exact),
        cmocka_unit_test(section_ellipse_moments_are_exact),
        cmocka_unit_test(section_l_shape_matches_polygon_and_composite),
        cmocka_unit_test(section_polygon_is_rotation_and_translation_invariant),
        cmocka_unit_test(section_meshes_are_valid),
        cmocka_unit_test(section_rectangle_J_matches_series),
        cmocka_unit_test(section_rectangle_J_converges_as_h4),
        cmocka_unit_test(section_ellipse_J_matches_closed_form),
        cmocka_unit_test(section_circle_has_no_warping),
        cmocka_unit_test(section_warping_energy_identity_and_zero_mean),
        cmocka_unit_test(section_ellipse_warping_is_exact),
        cmocka_unit_test(section_ellipse_torsion_shear),
        cmocka_unit_test(section_rectangle_bending_and_axial_stress),
        cmocka_unit_test(section_max_value_equals_gradient_path),
        cmocka_unit_test(section_bad_definitions_are_rejected),
        cmocka_unit_test(section_default_sections_have_bounded_meshes),
        cmocka_unit_test(section_magnitudes_scale_exactly_or_are_refused),
        cmocka_unit_test(section_extreme_rectangles_are_refused),
        cmocka_unit_test(mesh2d_meshes_any_magnitude_at_unit_size),
    };
    return cmocka_run_group_tests_name("section", tests, NULL, NULL);
}
