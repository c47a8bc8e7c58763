/* Closest point of one triangle (see triangle.h).
 *
 * The projection of x onto the triangle's plane is inside the triangle exactly when its three
 * barycentric coordinates are positive; then it is the closest point (a face point). Else
 * the closest point lies on the boundary (a zero coordinate: the projection is on an edge's
 * line, and the edge's closest point is that projection): the nearest of the closest points
 * (each the clamped projection onto the segment; clamped to an end, a vertex) of the edges
 * whose lines the projection is beyond or on.
 * The barycentric coordinates come from the signed areas n · ((v_j − x) × (v_k − x)), which do
 * not change when x moves along n, divided by twice the area: cross products of edge vectors
 * keep their relative accuracy for thin triangles (unlike the Gram determinant
 * |ab|²|ac|² − (ab·ac)², which loses it quadratically in the smallest angle). */
#include "geom/triangle.h"

#include <math.h>

#include "geom/vec3.h"

/* Signed area weight of corner i: twice the area of (x, v_j, v_k) projected on n. */
static double corner_weight(const double *const v[3], const double n[3], const double x[3], int i)
{
    double p[3], q[3], c[3];
    v3_sub(v[(i + 1) % 3], x, p);
    v3_sub(v[(i + 2) % 3], x, q);
    v3_cross(p, q, c);
    return v3_dot(c, n);
}

/* Closest point of edge k (corner k to corner k + 1) into out. */
static void edge_closest(const double *const v[3], int k, const double x[3], csi_triangle_point *out)
{
    const double *a = v[k], *b = v[(k + 1) % 3];
    double ab[3], ax[3];
    v3_sub(b, a, ab);
    v3_sub(x, a, ax);
    double t = v3_dot(ax, ab) / v3_dot(ab, ab);
    out->bary[0] = out->bary[1] = out->bary[2] = 0;
    if (t <= 0) {
        v3_copy(a, out->point);
        out->feature = CS_TRIMESH_VERTEX, out->local = k, out->bary[k] = 1;
    } else if (t >= 1) {
        v3_copy(b, out->point);
        out->feature = CS_TRIMESH_VERTEX, out->local = (k + 1) % 3, out->bary[(k + 1) % 3] = 1;
    } else {
        v3_axpy(a, t, ab, out->point);
        out->feature = CS_TRIMESH_EDGE, out->local = k;
        out->bary[k] = 1 - t, out->bary[(k + 1) % 3] = t;
    }
    double d[3];
    v3_sub(x, out->point, d);
    out->sqdist = v3_dot(d, d);
}

/* Barycentric coordinates of the face point p from the signed area weights w. Each weight has
 * an error of ε ℓ² (ℓ the longest edge), relative error ε ℓ² / (2 area) for a thin triangle:
 * taken separately they would put Σ λ_i v_i off p by that much along the longest edge. So only
 * the weight of the corner opposite the longest edge comes from w; the other two follow from the
 * projection of p onto that edge, which is exact to rounding along it. */
static void face_bary(const double *const v[3], const double w[3], const double p[3], double bary[3])
{
    double len2[3], e[3], q[3];
    for (int k = 0; k < 3; ++k) {
        v3_sub(v[(k + 2) % 3], v[(k + 1) % 3], e);
        len2[k] = v3_dot(e, e);
    }
    int k = len2[0] >= len2[1] ? (len2[0] >= len2[2] ? 0 : 2) : (len2[1] >= len2[2] ? 1 : 2);
    int i = (k + 1) % 3, j = (k + 2) % 3;
    double lk = w[k] / (w[0] + w[1] + w[2]), kc[3];
    v3_sub(v[j], v[i], e);
    v3_sub(p, v[i], q);
    v3_sub(v[k], v[i], kc);
    v3_axpy(q, -lk, kc, q);
    double lj = v3_dot(q, e) / len2[k];
    lj = lj < 0 ? 0 : (lj > 1 - lk ? 1 - lk : lj);
    bary[k] = lk, bary[j] = lj, bary[i] = 1 - lk - lj;
}

void csi_triangle_closest(const double *const v[3], const double n[3], const double x[3], csi_triangle_point *out)
{
    double w[3];
    for (int i = 0; i < 3; ++i) w[i] = corner_weight(v, n, x, i);
    if (w[0] > 0 && w[1] > 0 && w[2] > 0) {
        double ax[3];
        v3_sub(x, v[0], ax);
        double s = v3_dot(ax, n);
        v3_axpy(x, -s, n, out->point);
        out->sqdist = s * s;
        face_bary(v, w, out->point, out->bary);
        out->feature = CS_TRIMESH_FACE, out->local = -1;
        return;
    }
    /* the closest point is on an edge whose line the projection is beyond or on (weight of the
     * opposite corner ≤ 0): inside an edge, the projection is beyond its line; at a corner, the
     * projection is beyond one of the corner's two edges, and that edge ends there */
    out->sqdist = INFINITY;
    for (int i = 0; i < 3; ++i) {
        if (w[i] > 0) continue;
        csi_triangle_point e;
        edge_closest(v, (i + 1) % 3, x, &e);
        if (e.sqdist < out->sqdist) *out = e;
    }
}
