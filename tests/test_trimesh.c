/* Tests of triangle meshes and their closest-point queries: the one-triangle query against an
 * independent quad-precision computation and the optimality condition of a projection onto a
 * convex set; the hierarchy against brute force over all triangles on bumpy spheres, height
 * fields and fans of needle triangles, for points on, near and far from the surface; the
 * gradient and per-feature Hessian of ½‖x − p(x)‖² against central differences; the refused
 * definitions; the query speed. */
#include <float.h>
#include <string.h>

#include "cshell/trimesh.h"
#include "geom/triangle.h"
#include "geom/trimesh_internal.h"
#include "mesh_gen.h"
#include "test_alloc.h"

/* ---- references -------------------------------------------------------------------------- */

/* quad precision (GCC and Clang on x86-64): the Gram matrix of a needle 1e-9 wide has a
 * determinant 1e-18 of its entries, beyond quad precision's 64-bit mantissa */
typedef __float128 ld;

/* Squared distance from x to segment [a, b] in quad precision. */
static ld ref_segment(const ld a[3], const ld b[3], const ld x[3])
{
    ld ab[3], ax[3], s = 0, l = 0;
    for (int k = 0; k < 3; ++k) ab[k] = b[k] - a[k], ax[k] = x[k] - a[k], s += ab[k] * ax[k], l += ab[k] * ab[k];
    ld t = s / l;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    ld d = 0;
    for (int k = 0; k < 3; ++k) {
        ld e = x[k] - (a[k] + t * ab[k]);
        d += e * e;
    }
    return d;
}

/* Squared distance from x to a triangle, independently of the library: the normal equations of
 * the projection onto the plane (Gram matrix, Cramer's rule) in quad precision, else the nearest of
 * the three segments. */
static ld ref_triangle(const double *const v[3], const double x[3])
{
    ld a[3], b[3], c[3], p[3], e1[3], e2[3], r[3];
    for (int k = 0; k < 3; ++k) {
        a[k] = v[0][k], b[k] = v[1][k], c[k] = v[2][k], p[k] = x[k];
        e1[k] = b[k] - a[k], e2[k] = c[k] - a[k], r[k] = p[k] - a[k];
    }
    ld g11 = 0, g12 = 0, g22 = 0, r1 = 0, r2 = 0;
    for (int k = 0; k < 3; ++k)
        g11 += e1[k] * e1[k], g12 += e1[k] * e2[k], g22 += e2[k] * e2[k], r1 += e1[k] * r[k], r2 += e2[k] * r[k];
    ld det = g11 * g22 - g12 * g12, s = (r1 * g22 - r2 * g12) / det, t = (g11 * r2 - g12 * r1) / det;
    if (s >= 0 && t >= 0 && s + t <= 1) {
        ld d = 0;
        for (int k = 0; k < 3; ++k) {
            ld e = r[k] - s * e1[k] - t * e2[k];
            d += e * e;
        }
        return d;
    }
    ld d = ref_segment(a, b, p), d2 = ref_segment(b, c, p), d3 = ref_segment(c, a, p);
    return d < d2 ? (d < d3 ? d : d3) : (d2 < d3 ? d2 : d3);
}

/* Worst violation of the optimality condition of the projection p of x onto the convex
 * triangle, (x − p) · (v_k − p) ≤ 0 for its corners v_k: the largest (x − p) · u_k, u_k the unit
 * vector from p to v_k, relative to |x − p| + ℓ (ℓ the longest edge; rounding of p at the
 * triangle's scale); and the distance of p from the point of its barycentric coordinates,
 * relative to ℓ. */
static double certificate(const double *const v[3], const double x[3], const csi_triangle_point *q, double *bary_err)
{
    double worst = 0, size = 0, pb[3] = {0, 0, 0}, dist = sqrt(q->sqdist);
    for (int k = 0; k < 3; ++k) {
        double e[3];
        for (int i = 0; i < 3; ++i) e[i] = v[(k + 1) % 3][i] - v[k][i];
        size = fmax(size, sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
    }
    for (int k = 0; k < 3; ++k) {
        double dot = 0, nv = 0;
        for (int i = 0; i < 3; ++i) {
            double vp = v[k][i] - q->point[i];
            dot += (x[i] - q->point[i]) * vp, nv += vp * vp;
            pb[i] += q->bary[k] * v[k][i];
        }
        if (nv > 0) worst = fmax(worst, dot / sqrt(nv) / (dist + size));
        assert_true(q->bary[k] >= 0 && q->bary[k] <= 1);
    }
    double e = 0;
    for (int i = 0; i < 3; ++i) e += (pb[i] - q->point[i]) * (pb[i] - q->point[i]);
    *bary_err = sqrt(e) / size;
    return worst;
}

/* ---- one triangle ------------------------------------------------------------------------ */

/* The one-triangle query on random triangles from well shaped to needles and slivers (smallest
 * angle down to 1e-9 rad), for points in the plane, near it and far off: the distance agrees
 * with the quad-precision reference, the point satisfies the optimality condition, its feature
 * matches its barycentric coordinates. */
static void trimesh_triangle_query_matches_reference(void **state)
{
    (void)state;
    cs_test_rng rng = {0x5eed1234abcdULL};
    double worst_d = 0, worst_cert = 0, worst_bary = 0;
    int count[3] = {0, 0, 0};
    for (int trial = 0; trial < 20000; ++trial) {
        double a[3], b[3], c[3];
        for (int k = 0; k < 3; ++k) a[k] = cs_test_uniform(&rng, -1, 1), b[k] = cs_test_uniform(&rng, -1, 1);
        /* c near the line ab by a factor 10^-(0..9): needles and slivers */
        double s = cs_test_uniform(&rng, -0.5, 1.5), thin = pow(10, -cs_test_uniform(&rng, 0, 9));
        for (int k = 0; k < 3; ++k) c[k] = a[k] + s * (b[k] - a[k]) + thin * cs_test_uniform(&rng, -1, 1);
        double n[3], a2;
        if (csi_trimesh_degenerate(a, b, c, n, &a2)) continue;
        const double *const v[3] = {a, b, c};
        /* barycentric weights in [-0.3, 1.3], inside the triangle about a third of the time */
        double w1 = cs_test_uniform(&rng, -0.3, 1.3), w2 = cs_test_uniform(&rng, -0.3, 1.3), x[3];
        if (trial % 3 == 0 && w1 > 0 && w2 > 0 && w1 + w2 > 1) w1 = 1 - w1, w2 = 1 - w2;
        for (int k = 0; k < 3; ++k) x[k] = a[k] + w1 * (b[k] - a[k]) + w2 * (c[k] - a[k]);
        int kind = trial % 4;
        double off = kind == 0 ? 0 : (kind == 1 ? 1e-9 : (kind == 2 ? 0.5 : 1e4));
        for (int k = 0; k < 3; ++k) x[k] += off * (n[k] + 0.3 * cs_test_uniform(&rng, -1, 1));
        csi_triangle_point q;
        csi_triangle_closest(v, n, x, &q);
        double ref = sqrt((double)ref_triangle(v, x)), got = sqrt(q.sqdist);
        double scale = fmax(ref, 2.0); /* distances of points in the plane: relative to the triangle's size */
        worst_d = fmax(worst_d, fabs(got - ref) / scale);
        double be, cert = certificate(v, x, &q, &be);
        worst_cert = fmax(worst_cert, cert);
        worst_bary = fmax(worst_bary, be);
        ++count[q.feature];
        int zeros = (q.bary[0] == 0) + (q.bary[1] == 0) + (q.bary[2] == 0);
        assert_int_equal(zeros, q.feature == CS_TRIMESH_FACE ? 0 : (q.feature == CS_TRIMESH_EDGE ? 1 : 2));
        if (q.feature == CS_TRIMESH_VERTEX) assert_true(q.bary[q.local] == 1 && memcmp(q.point, v[q.local], sizeof q.point) == 0);
        if (q.feature == CS_TRIMESH_FACE) assert_int_equal(q.local, -1);
    }
    printf("    %d face, %d edge, %d vertex points\n", count[0], count[1], count[2]);
    assert_true(count[0] > 1000 && count[1] > 1000 && count[2] > 1000);
    CS_CHECK_REL("distance vs quad-precision reference", worst_d, 1e-13);
    CS_CHECK_REL("optimality (x-p).(v-p) <= 0", worst_cert, 1e-13);
    CS_CHECK_REL("point vs its barycentric coordinates", worst_bary, 1e-14);
}

/* ---- meshes against brute force ----------------------------------------------------------- */

/* The closest point over all triangles, one by one (the reference of the hierarchy). */
static double brute_force(const cs_trimesh *m, const double x[3], int64_t *tri)
{
    double best = INFINITY;
    const int64_t *t = cs_trimesh_triangles(m);
    const double *v = cs_trimesh_vertices(m);
    for (int64_t i = 0; i < cs_trimesh_ntriangles(m); ++i) {
        const double *const c[3] = {v + 3 * t[3 * i], v + 3 * t[3 * i + 1], v + 3 * t[3 * i + 2]};
        double n[3];
        cs_trimesh_normal(m, i, n);
        csi_triangle_point q;
        csi_triangle_closest(c, n, x, &q);
        if (q.sqdist < best) best = q.sqdist, *tri = i;
    }
    return best;
}

/* A random query point: on the mesh (a vertex, an edge point or a face point), near it (within
 * 1% of the diagonal), around it (within the box grown by half the diagonal) or far away (10^3 to
 * 10^6 diagonals). */
static void random_query(const cs_trimesh *m, cs_test_rng *rng, int kind, double x[3])
{
    double lo[3], hi[3], diag = cs_trimesh_diagonal(m);
    cs_trimesh_bbox(m, lo, hi);
    int64_t t = (int64_t)cs_test_uniform(rng, 0, (double)cs_trimesh_ntriangles(m));
    const int64_t *tri = cs_trimesh_triangles(m) + 3 * t;
    const double *v = cs_trimesh_vertices(m);
    double w[3] = {cs_test_uniform(rng, 0, 1), cs_test_uniform(rng, 0, 1), 0};
    if (w[0] + w[1] > 1) w[0] = 1 - w[0], w[1] = 1 - w[1];
    w[2] = 1 - w[0] - w[1];
    int sub = (int)cs_test_uniform(rng, 0, 3);
    if (kind == 0 && sub == 0) w[0] = 1, w[1] = w[2] = 0;     /* a vertex */
    else if (kind == 0 && sub == 1) w[2] = 0, w[1] = 1 - w[0]; /* an edge point */
    for (int k = 0; k < 3; ++k) {
        x[k] = w[0] * v[3 * tri[0] + k] + w[1] * v[3 * tri[1] + k] + w[2] * v[3 * tri[2] + k];
        if (kind == 1) x[k] += 0.01 * diag * cs_test_uniform(rng, -1, 1);
        if (kind == 2) x[k] = cs_test_uniform(rng, lo[k] - 0.5 * diag, hi[k] + 0.5 * diag);
    }
    if (kind == 3) {
        double d[3] = {cs_test_uniform(rng, -1, 1), cs_test_uniform(rng, -1, 1), cs_test_uniform(rng, -1, 1)};
        double r = pow(10, cs_test_uniform(rng, 3, 6)) * diag / sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; ++k) x[k] += r * d[k];
    }
}

/* Hierarchy against brute force on one mesh: distances agree to 1e-14 of the larger of the
 * distance and the diagonal (points on the mesh are at distance ~1e-16 of it, not 0), the hit's
 * triangle has that distance, its point is on the surface. */
static void check_against_brute_force(const char *label, const cs_trimesh *m, int nq, uint64_t seed)
{
    cs_test_rng rng = {seed};
    double diag = cs_trimesh_diagonal(m), worst[4] = {0, 0, 0, 0}, worst_on = 0;
    for (int i = 0; i < nq; ++i) {
        int kind = i % 4;
        double x[3];
        random_query(m, &rng, kind, x);
        cs_trimesh_hit h;
        cs_error err;
        assert_int_equal(cs_trimesh_closest(m, x, &h, &err), CS_OK);
        int64_t bt = -1;
        double bd = sqrt(brute_force(m, x, &bt)), d = sqrt(h.sqdist);
        worst[kind] = fmax(worst[kind], fabs(d - bd) / fmax(bd, diag));
        if (kind == 0) worst_on = fmax(worst_on, d / diag);
        /* the hit's own triangle gives its distance */
        const int64_t *tri = cs_trimesh_triangles(m) + 3 * h.triangle;
        const double *v = cs_trimesh_vertices(m);
        const double *const c[3] = {v + 3 * tri[0], v + 3 * tri[1], v + 3 * tri[2]};
        double rd = sqrt((double)ref_triangle(c, x));
        if (!(rd <= bd + 1e-13 * fmax(bd, diag)))
            fail_msg("%s: x = (%.17g, %.17g, %.17g): triangle %lld at %.17g by the reference, %.17g by the query", label,
                     x[0], x[1], x[2], (long long)h.triangle, rd, bd);
        double e = 0;
        for (int k = 0; k < 3; ++k) e += (x[k] - h.point[k]) * (x[k] - h.point[k]);
        assert_true(fabs(sqrt(e) - d) <= 1e-14 * fmax(d, diag));
    }
    char name[96];
    const char *kinds[4] = {"on", "near", "around", "far"};
    for (int k = 0; k < 4; ++k) {
        snprintf(name, sizeof name, "%s: distance vs brute force, %s", label, kinds[k]);
        CS_CHECK_REL(name, worst[k], 1e-14);
    }
    snprintf(name, sizeof name, "%s: distance of points on the mesh / diagonal", label);
    CS_CHECK_REL(name, worst_on, 1e-14);
}

static void trimesh_closest_matches_brute_force(void **state)
{
    (void)state;
    cs_test_rng rng = {0xabcdef12345ULL};
    test_mesh s = test_mesh_sphere(40, 80, 0.05, &rng);
    test_mesh h = test_mesh_heightfield(60, 45, 2.0, 1.5, 0.2, 0.01, &rng);
    /* slivers: a strip 1e-6 wide (triangles of aspect ratio 5000) and needles 1e-7 rad wide */
    test_mesh strip = test_mesh_heightfield(200, 1, 1.0, 1e-6, 0.0, 1e-9, &rng);
    test_mesh fan = test_mesh_fan(3000, 1e-7);
    const struct {
        const char *label;
        test_mesh *m;
        int nq;
    } cases[] = {{"sphere", &s, 2000}, {"height field", &h, 2000}, {"thin strip", &strip, 2000}, {"needle fan", &fan, 1000}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        cs_trimesh *m = test_mesh_create(cases[c].m);
        printf("    %s: %lld triangles, hierarchy depth %d, %lld nodes\n", cases[c].label,
               (long long)cs_trimesh_ntriangles(m), m->bvh.depth, (long long)m->bvh.nnodes);
        check_against_brute_force(cases[c].label, m, cases[c].nq, 77 + c);
        cs_trimesh_destroy(&m);
        assert_null(m);
        test_mesh_free(cases[c].m);
    }
}

/* Points exactly at the vertices, on the edges and at the face centroids are at distance 0 (or
 * rounding), with the matching feature at vertices. */
static void trimesh_points_on_the_mesh(void **state)
{
    (void)state;
    cs_test_rng rng = {99};
    test_mesh g = test_mesh_heightfield(20, 20, 1.0, 1.0, 0.3, 0.02, &rng);
    cs_trimesh *m = test_mesh_create(&g);
    double worst = 0;
    for (int64_t t = 0; t < g.nt; ++t) {
        const int64_t *tri = g.t + 3 * t;
        for (int k = 0; k < 3; ++k) {
            cs_trimesh_hit h;
            assert_int_equal(cs_trimesh_closest(m, g.v + 3 * tri[k], &h, NULL), CS_OK);
            assert_true(h.sqdist == 0);
            assert_int_equal(h.feature, CS_TRIMESH_VERTEX);
            assert_int_equal(h.vertex, tri[k]);
            double mid[3], cen[3];
            for (int i = 0; i < 3; ++i) {
                mid[i] = 0.5 * (g.v[3 * tri[k] + i] + g.v[3 * tri[(k + 1) % 3] + i]);
                cen[i] = (g.v[3 * tri[0] + i] + g.v[3 * tri[1] + i] + g.v[3 * tri[2] + i]) / 3;
            }
            assert_int_equal(cs_trimesh_closest(m, mid, &h, NULL), CS_OK);
            worst = fmax(worst, sqrt(h.sqdist));
            assert_int_equal(cs_trimesh_closest(m, cen, &h, NULL), CS_OK);
            worst = fmax(worst, sqrt(h.sqdist));
        }
    }
    CS_CHECK_REL("edge midpoints and centroids: distance / diagonal", worst / cs_trimesh_diagonal(m), 1e-15);
    cs_trimesh_destroy(&m);
    test_mesh_free(&g);

    /* Found by fuzzing: a corner was reported at 5e-17 from a face of another triangle, whose
     * rounded distance to its plane had skipped the triangle the corner belongs to. */
    double v[] = {1, 4, 1, -0.0, 0, -1, -0.0, 1, -0.0, -4, -1, 6};
    int64_t t[] = {0, 1, 2, 0, 3, 1, 0, 1, 2, 0, 2, 3, 0, 3, 1, 0, 1, 3, 0, 3, 1, 0, 1, 3};
    cs_trimesh_def d = cs_trimesh_def_default();
    d.nvertices = 4, d.vertices = v, d.ntriangles = 8, d.triangles = t;
    cs_error err;
    m = cs_trimesh_create(&d, &err);
    assert_non_null(m);
    for (int i = 0; i < 4; ++i) {
        cs_trimesh_hit h;
        assert_int_equal(cs_trimesh_closest(m, v + 3 * i, &h, NULL), CS_OK);
        assert_true(h.sqdist == 0 && h.feature == CS_TRIMESH_VERTEX && h.vertex == i);
    }
    cs_trimesh_destroy(&m);
}

/* ---- derivatives ------------------------------------------------------------------------ */

/* The feature a hit lies on as mesh entities: (face, triangle), (edge, its two vertices) or
 * (vertex, vertex), so that an edge or vertex found from a neighbouring triangle is the same. */
static void feature_key(const cs_trimesh *m, const cs_trimesh_hit *h, int64_t key[3])
{
    const int64_t *t = cs_trimesh_triangles(m) + 3 * h->triangle;
    key[0] = h->feature;
    if (h->feature == CS_TRIMESH_FACE) key[1] = h->triangle, key[2] = -1;
    else if (h->feature == CS_TRIMESH_VERTEX) key[1] = h->vertex, key[2] = -1;
    else {
        int64_t a = t[h->local], b = t[(h->local + 1) % 3];
        key[1] = a < b ? a : b, key[2] = a < b ? b : a;
    }
}

static double half_sqdist(const cs_trimesh *m, const double x[3], cs_trimesh_hit *h)
{
    assert_int_equal(cs_trimesh_closest(m, x, h, NULL), CS_OK);
    return 0.5 * h->sqdist;
}

/* Gradient x − p and the per-feature Hessian of d = ½‖x − p(x)‖² against central differences at
 * points whose six difference points keep the feature (the Hessian jumps across a switch). */
static void trimesh_distance_derivatives_match_finite_differences(void **state)
{
    (void)state;
    cs_test_rng rng = {4242};
    test_mesh s = test_mesh_sphere(16, 32, 0.002, &rng);
    test_mesh g = test_mesh_heightfield(12, 10, 1.0, 0.8, 0.3, 0.01, &rng);
    double worst_g[3] = {0, 0, 0}, worst_h[3] = {0, 0, 0};
    int tested[3] = {0, 0, 0}, skipped = 0;
    for (int which = 0; which < 2; ++which) {
        cs_trimesh *m = test_mesh_create(which ? &g : &s);
        double diag = cs_trimesh_diagonal(m), h = 1e-6 * diag;
        for (int i = 0; i < 3000; ++i) {
            double x[3];
            random_query(m, &rng, 2, x); /* around the mesh: faces, edges and vertices closest */
            cs_trimesh_hit hit, hp, hm;
            half_sqdist(m, x, &hit);
            int64_t key[3], kp[3], km[3];
            feature_key(m, &hit, key);
            double g_fd[3], H_fd[9], grad[3];
            bool same = true;
            for (int k = 0; k < 3 && same; ++k) {
                double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
                xp[k] += h, xm[k] -= h;
                double dp = half_sqdist(m, xp, &hp), dm = half_sqdist(m, xm, &hm);
                feature_key(m, &hp, kp), feature_key(m, &hm, km);
                same = memcmp(kp, key, sizeof key) == 0 && memcmp(km, key, sizeof key) == 0;
                g_fd[k] = (dp - dm) / (2 * h);
                /* column k of the Hessian: the difference of the gradients x − p */
                for (int r = 0; r < 3; ++r) H_fd[3 * r + k] = ((xp[r] - hp.point[r]) - (xm[r] - hm.point[r])) / (2 * h);
            }
            if (!same) {
                ++skipped;
                continue;
            }
            for (int k = 0; k < 3; ++k) grad[k] = x[k] - hit.point[k];
            int f = hit.feature;
            worst_g[f] = fmax(worst_g[f], cs_test_rel_err(g_fd, grad, 3, 1e-3 * diag));
            worst_h[f] = fmax(worst_h[f], cs_test_rel_err(H_fd, hit.hessian, 9, 1.0));
            ++tested[f];
        }
        cs_trimesh_destroy(&m);
    }
    printf("    tested %d face, %d edge, %d vertex points (%d skipped at feature switches)\n", tested[0], tested[1],
           tested[2], skipped);
    assert_true(tested[0] > 200 && tested[1] > 100 && tested[2] > 100);
    const char *names[3] = {"face", "edge", "vertex"};
    for (int f = 0; f < 3; ++f) {
        char label[64];
        snprintf(label, sizeof label, "gradient x - p, %s", names[f]);
        CS_CHECK_REL(label, worst_g[f], 1e-8);
        snprintf(label, sizeof label, "Hessian, %s", names[f]);
        CS_CHECK_REL(label, worst_h[f], 1e-8);
    }
    test_mesh_free(&s);
    test_mesh_free(&g);
}

/* ---- definitions ------------------------------------------------------------------------ */

static void expect_refused(const cs_trimesh_def *def, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *m = cs_trimesh_create(def, &err);
    assert_null(m);
    assert_int_equal(err.status, CS_ERR_INVALID);
    printf("    refused: %s\n", err.message);
    assert_string_equal(err.message, message);
}

/* Bad definitions are refused with a message naming the vertex or triangle; degenerate
 * triangles are refused or dropped; the accessors report what was built. */
static void trimesh_definitions_are_checked(void **state)
{
    (void)state;
    double v[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 1, 1, 1};
    int64_t t[] = {0, 1, 2, 0, 1, 3, 1, 3, 4};
    double uv[] = {0, 0, 1, 0, 0, 1, 2, 0, 1, 1};
    cs_trimesh_def d = cs_trimesh_def_default();
    expect_refused(NULL, "trimesh: the definition is NULL");
    expect_refused(&d, "trimesh: needs at least one vertex and one triangle (0 vertices, 0 triangles)");
    d.nvertices = 5, d.vertices = v, d.ntriangles = 3, d.triangles = t, d.uvs = uv;
    /* triangle 1 (0, 1, 3) is collinear */
    expect_refused(&d, "trimesh: triangle 1 (vertices 0, 1, 3) has zero area");
    d.drop_degenerate = true;
    cs_error err;
    cs_trimesh *m = cs_trimesh_create(&d, &err);
    assert_non_null(m);
    assert_int_equal(cs_trimesh_ntriangles(m), 2);
    assert_int_equal(cs_trimesh_ndropped(m), 1);
    assert_int_equal(cs_trimesh_nvertices(m), 5);
    assert_true(cs_trimesh_triangles(m)[3] == 1 && cs_trimesh_triangles(m)[4] == 3 && cs_trimesh_triangles(m)[5] == 4);
    assert_true(cs_trimesh_uvs(m) && cs_trimesh_uvs(m)[6] == 2);
    /* area: 1/2 + |(1,0,0) x (0,1,1)| / 2 = (1 + sqrt 2) / 2 */
    assert_true(fabs(cs_trimesh_area(m) - 0.5 * (1 + sqrt(2.0))) < 1e-15);
    double lo[3], hi[3], n[3];
    cs_trimesh_bbox(m, lo, hi);
    assert_true(lo[0] == 0 && lo[1] == 0 && lo[2] == 0 && hi[0] == 2 && hi[1] == 1 && hi[2] == 1);
    assert_true(fabs(cs_trimesh_diagonal(m) - sqrt(6.0)) < 1e-15);
    cs_trimesh_normal(m, 0, n);
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 1);
    cs_trimesh_destroy(&m);
    cs_trimesh_destroy(&m); /* a pointer to NULL */
    /* all dropped */
    int64_t flat[] = {0, 1, 3, 0, 0, 2};
    d.triangles = flat, d.ntriangles = 2;
    expect_refused(&d, "trimesh: all 2 triangles have zero area");
    d.drop_degenerate = false, d.triangles = t, d.ntriangles = 1;
    int64_t bad_index[] = {0, 1, 5};
    d.triangles = bad_index;
    expect_refused(&d, "trimesh: triangle 0 refers to vertex 5, out of range (5 vertices)");
    bad_index[2] = -1;
    expect_refused(&d, "trimesh: triangle 0 refers to vertex -1, out of range (5 vertices)");
    d.triangles = t;
    v[7] = NAN;
    expect_refused(&d, "trimesh: vertex 2 has a coordinate that is not finite or beyond 1e150");
    v[7] = 2e150;
    expect_refused(&d, "trimesh: vertex 2 has a coordinate that is not finite or beyond 1e150");
    v[7] = 1;
    uv[9] = INFINITY;
    expect_refused(&d, "trimesh: vertex 4 has a texture coordinate that is not finite");
    uv[9] = 1;
    /* a triangle too small to compute with, and a sliver collinear up to rounding */
    double tiny[] = {0, 0, 0, 1e-141, 0, 0, 0, 1e-141, 0};
    d.vertices = tiny, d.nvertices = 3, d.uvs = NULL;
    expect_refused(&d, "trimesh: triangle 0 (vertices 0, 1, 2) has zero area");
    double sliver[] = {0, 0, 0, 1, 0, 0, 0.5, 1e-15, 0};
    d.vertices = sliver;
    expect_refused(&d, "trimesh: triangle 0 (vertices 0, 1, 2) has zero area");
    sliver[7] = 1e-12; /* thin but proper */
    m = cs_trimesh_create(&d, &err);
    assert_non_null(m);
    cs_trimesh_hit h;
    double x[3] = {0.5, 1e-13, 1e-3};
    assert_int_equal(cs_trimesh_closest(m, x, &h, &err), CS_OK);
    assert_int_equal(h.feature, CS_TRIMESH_FACE);
    assert_true(fabs(sqrt(h.sqdist) - 1e-3) < 1e-18);
    /* queries: not finite, too far; the batch names the point */
    x[1] = NAN;
    assert_int_equal(cs_trimesh_closest(m, x, &h, &err), CS_ERR_INVALID);
    printf("    refused: %s\n", err.message);
    assert_non_null(strstr(err.message, "not finite or beyond 1e150"));
    double xs[6] = {0, 0, 1, 0, 0, -1e151};
    cs_trimesh_hit hs[2];
    assert_int_equal(cs_trimesh_closest_batch(m, 2, xs, hs, &err), CS_ERR_INVALID);
    printf("    refused: %s\n", err.message);
    assert_non_null(strstr(err.message, "query point 1 "));
    xs[5] = 1e150;
    assert_int_equal(cs_trimesh_closest_batch(m, 2, xs, hs, &err), CS_OK);
    assert_true(hs[0].sqdist == 1 && fabs(hs[1].sqdist / 1e300 - 1) < 1e-15);
    cs_trimesh_destroy(&m);
}

/* Every allocation of cs_trimesh_create may fail: then NULL, CS_ERR_NOMEM, nothing leaked. */
static void trimesh_create_survives_allocation_failures(void **state)
{
    (void)state;
    cs_test_rng rng = {5};
    test_mesh g = test_mesh_heightfield(6, 5, 1.0, 1.0, 0.2, 0.0, &rng);
    cs_alloc_stats s0 = cs_alloc_stats_get();
    test_alloc_install();
    test_alloc_fail_at(0);
    cs_error err;
    cs_trimesh *m = cs_trimesh_create(&g.def, &err);
    long n = test_alloc_calls();
    assert_non_null(m);
    cs_trimesh_destroy(&m);
    for (long k = 1; k <= n; ++k) {
        test_alloc_fail_at(k);
        m = cs_trimesh_create(&g.def, &err);
        if (m) fail_msg("allocation %ld of %ld failed, but cs_trimesh_create succeeded", k, n);
        assert_int_equal(err.status, CS_ERR_NOMEM);
        assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
    }
    test_alloc_uninstall();
    printf("    cs_trimesh_create: %ld allocations, each failure reported\n", n);
    test_mesh_free(&g);
}

/* ---- speed (printed, not asserted) --------------------------------------------------------- */

typedef struct count_ctx {
    const cs_trimesh *m;
    const double *x;
} count_ctx;

/* The library's visitor, for counting the boxes and triangles a query tests. */
static double count_visit(void *ctx, int64_t t, double best)
{
    count_ctx *c = ctx;
    const int64_t *tri = cs_trimesh_triangles(c->m) + 3 * t;
    const double *v = cs_trimesh_vertices(c->m);
    const double *const p[3] = {v + 3 * tri[0], v + 3 * tri[1], v + 3 * tri[2]};
    double n[3];
    cs_trimesh_normal(c->m, t, n);
    csi_triangle_point q;
    csi_triangle_closest(p, n, c->x, &q);
    (void)best;
    return q.sqdist;
}

/* Queries per second near the surface; boxes and triangles tested per query. */
static double queries_per_second(const cs_trimesh *m, int nq, uint64_t seed, double *nodes, double *prims)
{
    cs_test_rng rng = {seed};
    double *x = cs_malloc((size_t)nq * 3 * sizeof *x);
    for (int i = 0; i < nq; ++i) random_query(m, &rng, 1, x + 3 * i);
    int64_t nn = 0, np = 0;
    for (int i = 0; i < nq; ++i) {
        count_ctx c = {m, x + 3 * i};
        csi_bvh_nearest(&m->bvh, x + 3 * i, INFINITY, count_visit, &c, &nn, &np);
    }
    *nodes = (double)nn / nq, *prims = (double)np / nq;
    cs_trimesh_hit h;
    double t0 = cs_clock_seconds(), sum = 0;
    for (int i = 0; i < nq; ++i) {
        cs_trimesh_closest(m, x + 3 * i, &h, NULL);
        sum += h.sqdist;
    }
    double dt = cs_clock_seconds() - t0;
    cs_free(x);
    assert_true(sum >= 0);
    return nq / dt;
}

static void trimesh_query_speed(void **state)
{
    (void)state;
    cs_test_rng rng = {31337};
    test_mesh g = test_mesh_sphere(100, 200, 0.01, &rng);
    double t0 = cs_clock_seconds();
    cs_trimesh *m = test_mesh_create(&g);
    double t_build = cs_clock_seconds() - t0;
    double nodes, prims;
    double qps = queries_per_second(m, 100000, 1, &nodes, &prims);
    printf("    sphere, %lld triangles: SAH build %.3f s (depth %d), %.3g queries/s near the surface "
           "(%.1f boxes, %.1f triangles a query)\n",
           (long long)g.nt, t_build, m->bvh.depth, qps, nodes, prims);
    /* the same queries through a median-split hierarchy */
    csi_bvh sah = m->bvh;
    double *boxes = cs_malloc((size_t)g.nt * 6 * sizeof *boxes);
    for (int64_t t = 0; t < g.nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const int64_t *tri = cs_trimesh_triangles(m) + 3 * t;
            const double *v = cs_trimesh_vertices(m);
            boxes[6 * t + k] = fmin(v[3 * tri[0] + k], fmin(v[3 * tri[1] + k], v[3 * tri[2] + k]));
            boxes[6 * t + 3 + k] = fmax(v[3 * tri[0] + k], fmax(v[3 * tri[1] + k], v[3 * tri[2] + k]));
        }
    t0 = cs_clock_seconds();
    assert_int_equal(csi_bvh_build(boxes, g.nt, CSI_BVH_MEDIAN, &m->bvh, NULL), CS_OK);
    double t_med = cs_clock_seconds() - t0;
    double qps_med = queries_per_second(m, 100000, 1, &nodes, &prims);
    printf("    median-split build %.3f s (depth %d), %.3g queries/s (%.1f boxes, %.1f triangles a query)\n", t_med,
           m->bvh.depth, qps_med, nodes, prims);
    csi_bvh_free(&m->bvh);
    m->bvh = sah;
    /* brute force, for scale */
    cs_test_rng r2 = {1};
    double x[3];
    int64_t tri;
    t0 = cs_clock_seconds();
    for (int i = 0; i < 200; ++i) {
        random_query(m, &r2, 1, x);
        brute_force(m, x, &tri);
    }
    printf("    brute force %.3g queries/s\n", 200 / (cs_clock_seconds() - t0));
    cs_free(boxes);
    cs_trimesh_destroy(&m);
    test_mesh_free(&g);
}

int test_trimesh_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(trimesh_triangle_query_matches_reference),
        cmocka_unit_test(trimesh_closest_matches_brute_force),
        cmocka_unit_test(trimesh_points_on_the_mesh),
        cmocka_unit_test(trimesh_distance_derivatives_match_finite_differences),
        cmocka_unit_test(trimesh_definitions_are_checked),
        cmocka_unit_test(trimesh_create_survives_allocation_failures),
        cmocka_unit_test(trimesh_query_speed),
    };
    return cmocka_run_group_tests_name("trimesh", tests, NULL, NULL);
}
