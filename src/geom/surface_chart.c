/* Surfaces given as a triangle mesh with a uv parameterization (cshell/surface.h, "Mesh charts"):
 * S(u, v) by locating (u, v) in the mesh's uv triangles and interpolating the triangle's corners
 * linearly (barycentric coordinates), so S is continuous and piecewise linear, its first
 * derivatives piecewise constant and its second derivatives zero (docs/inverse.md "Mesh
 * surfaces"). The uv triangles are located through a uniform grid of buckets over the unit square. */
#include <math.h>
#include <string.h>

#include "geom/surface_internal.h"
#include "geom/vec3.h"

struct csi_surface_chart {
    int64_t nv, nt;
    double *x;       /* 3 nv positions */
    double *uv;      /* 2 nv texture coordinates, scaled to [0, 1]² by their bounding box */
    int64_t *tri;    /* 3 nt corners (triangles flat in uv dropped) */
    int64_t g;       /* buckets per direction */
    int64_t *start;  /* g² + 1 offsets into items */
    int64_t *items;  /* triangles per bucket */
    double area, lo[3], hi[3];
};

static int64_t bucket(int64_t g, double t)
{
    int64_t b = (int64_t)floor(t * (double)g);
    return b < 0 ? 0 : (b >= g ? g - 1 : b);
}

/* The uv bounding box of triangle t in buckets. */
static void tri_buckets(const csi_surface_chart *c, int64_t t, int64_t b[4])
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int k = 0; k < 3; ++k)
        for (int d = 0; d < 2; ++d) {
            double w = c->uv[2 * c->tri[3 * t + k] + d];
            lo[d] = fmin(lo[d], w), hi[d] = fmax(hi[d], w);
        }
    b[0] = bucket(c->g, lo[0]), b[1] = bucket(c->g, hi[0]), b[2] = bucket(c->g, lo[1]), b[3] = bucket(c->g, hi[1]);
}

void csi_surface_chart_destroy(csi_surface_chart **c)
{
    if (!c || !*c) return;
    cs_free((*c)->x), cs_free((*c)->uv), cs_free((*c)->tri), cs_free((*c)->start), cs_free((*c)->items);
    cs_free(*c);
    *c = NULL;
}

/* Fill the buckets: count, offsets, then the items (two passes over the triangles). */
static bool fill_buckets(csi_surface_chart *c)
{
    int64_t nb = c->g * c->g, total = 0, b[4];
    if (!(c->start = cs_calloc((size_t)nb + 1, sizeof(int64_t)))) return false;
    for (int64_t t = 0; t < c->nt; ++t) {
        tri_buckets(c, t, b);
        for (int64_t j = b[2]; j <= b[3]; ++j)
            for (int64_t i = b[0]; i <= b[1]; ++i) ++c->start[j * c->g + i + 1], ++total;
    }
    for (int64_t k = 0; k < nb; ++k) c->start[k + 1] += c->start[k];
    int64_t *fill = cs_malloc(sizeof(int64_t) * (size_t)nb);
    c->items = cs_malloc(sizeof(int64_t) * (size_t)(total > 0 ? total : 1));
    if (!fill || !c->items) {
        cs_free(fill);
        return false;
    }
    memcpy(fill, c->start, sizeof(int64_t) * (size_t)nb);
    for (int64_t t = 0; t < c->nt; ++t) {
        tri_buckets(c, t, b);
        for (int64_t j = b[2]; j <= b[3]; ++j)
            for (int64_t i = b[0]; i <= b[1]; ++i) c->items[fill[j * c->g + i]++] = t;
    }
    cs_free(fill);
    return true;
}

csi_surface_chart *csi_surface_chart_create(const cs_trimesh *mesh, const char *name, cs_error *err)
{
    const double *uv = cs_trimesh_uvs(mesh);
    if (!uv) {
        cs_error_set(err, CS_ERR_INVALID, "%s: the mesh has no texture coordinates (vt): a mesh surface needs its uv "
                     "chart", name);
        return NULL;
    }
    int64_t nv = cs_trimesh_nvertices(mesh), nt = cs_trimesh_ntriangles(mesh);
    csi_surface_chart *c = cs_calloc(1, sizeof *c);
    if (c) {
        c->nv = nv;
        c->x = cs_malloc(sizeof(double) * 3 * (size_t)nv), c->uv = cs_malloc(sizeof(double) * 2 * (size_t)nv);
        c->tri = cs_malloc(sizeof(int64_t) * 3 * (size_t)nt);
    }
    if (!c || !c->x || !c->uv || !c->tri) {
        csi_surface_chart_destroy(&c);
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", name);
        return NULL;
    }
    memcpy(c->x, cs_trimesh_vertices(mesh), sizeof(double) * 3 * (size_t)nv);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int64_t k = 0; k < nv; ++k)
        for (int d = 0; d < 2; ++d) lo[d] = fmin(lo[d], uv[2 * k + d]), hi[d] = fmax(hi[d], uv[2 * k + d]);
    if (!(hi[0] - lo[0] > 0 && hi[1] - lo[1] > 0 && isfinite(hi[0] - lo[0]) && isfinite(hi[1] - lo[1]))) {
        csi_surface_chart_destroy(&c);
        cs_error_set(err, CS_ERR_INVALID, "%s: the texture coordinates (vt) span no area", name);
        return NULL;
    }
    for (int64_t k = 0; k < nv; ++k)
        for (int d = 0; d < 2; ++d) c->uv[2 * k + d] = (uv[2 * k + d] - lo[d]) / (hi[d] - lo[d]);
    const int64_t *tri = cs_trimesh_triangles(mesh);
    for (int64_t t = 0; t < nt; ++t) { /* triangles flat in uv cannot be located */
        const double *a = c->uv + 2 * tri[3 * t], *b = c->uv + 2 * tri[3 * t + 1], *p = c->uv + 2 * tri[3 * t + 2];
        double det = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if (fabs(det) > 1e-14) memcpy(c->tri + 3 * c->nt++, tri + 3 * t, sizeof(int64_t) * 3);
    }
    if (c->nt == 0) {
        csi_surface_chart_destroy(&c);
        cs_error_set(err, CS_ERR_INVALID, "%s: every triangle is flat in the texture coordinates (vt)", name);
        return NULL;
    }
    c->g = (int64_t)ceil(sqrt((double)c->nt));
    if (c->g > 1024) c->g = 1024;
    if (!fill_buckets(c)) {
        csi_surface_chart_destroy(&c);
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", name);
        return NULL;
    }
    c->area = cs_trimesh_area(mesh);
    cs_trimesh_bbox(mesh, c->lo, c->hi);
    return c;
}

/* Barycentric coordinates of p in uv triangle t (l[1], l[2] of its corners 1, 2). */
static void barycentric(const csi_surface_chart *c, int64_t t, const double p[2], double l[3])
{
    const double *a = c->uv + 2 * c->tri[3 * t], *b = c->uv + 2 * c->tri[3 * t + 1], *q = c->uv + 2 * c->tri[3 * t + 2];
    double e1[2] = {b[0] - a[0], b[1] - a[1]}, e2[2] = {q[0] - a[0], q[1] - a[1]}, d[2] = {p[0] - a[0], p[1] - a[1]};
    double det = e1[0] * e2[1] - e1[1] * e2[0];
    l[1] = (d[0] * e2[1] - d[1] * e2[0]) / det, l[2] = (e1[0] * d[1] - e1[1] * d[0]) / det;
    l[0] = 1 - l[1] - l[2];
}

/* Squared uv distance from p to triangle t with its barycentric coordinates clamped onto it. */
static double clamp_to(const csi_surface_chart *c, int64_t t, const double p[2], double l[3])
{
    barycentric(c, t, p, l);
    if (l[0] >= 0 && l[1] >= 0 && l[2] >= 0) return 0;
    double best = INFINITY, bl[3] = {1, 0, 0};
    for (int e = 0; e < 3; ++e) { /* the closest point on each edge */
        int i = e, j = (e + 1) % 3;
        const double *a = c->uv + 2 * c->tri[3 * t + i], *b = c->uv + 2 * c->tri[3 * t + j];
        double ab[2] = {b[0] - a[0], b[1] - a[1]}, len2 = ab[0] * ab[0] + ab[1] * ab[1];
        double s = len2 > 0 ? ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2 : 0;
        s = s < 0 ? 0 : (s > 1 ? 1 : s);
        double dx = a[0] + s * ab[0] - p[0], dy = a[1] + s * ab[1] - p[1], d2 = dx * dx + dy * dy;
        if (d2 < best) {
            best = d2;
            bl[0] = bl[1] = bl[2] = 0;
            bl[i] = 1 - s, bl[j] = s;
        }
    }
    memcpy(l, bl, sizeof bl);
    return best;
}

/* The triangle holding (u, v) and its barycentric coordinates: a triangle of its bucket, else the
 * nearest in uv (a point of the square outside the chart takes its nearest point of the chart). */
static int64_t locate(const csi_surface_chart *c, const double p[2], double l[3])
{
    int64_t k = bucket(c->g, p[1]) * c->g + bucket(c->g, p[0]);
    const double tol = -1e-12;
    for (int64_t m = c->start[k]; m < c->start[k + 1]; ++m) {
        barycentric(c, c->items[m], p, l);
        if (l[0] >= tol && l[1] >= tol && l[2] >= tol) return c->items[m];
    }
    int64_t best = 0;
    double d2 = INFINITY, lt[3];
    for (int64_t t = 0; t < c->nt; ++t) {
        double d = clamp_to(c, t, p, lt);
        if (d < d2) d2 = d, best = t, memcpy(l, lt, sizeof lt);
    }
    return best;
}

void csi_surface_chart_eval(const csi_surface_chart *c, double u, double v, cs_surface_point *out)
{
    double p[2] = {u, v}, l[3];
    int64_t t = locate(c, p, l);
    const int64_t *tr = c->tri + 3 * t;
    const double *A = c->x + 3 * tr[0], *B = c->x + 3 * tr[1], *C = c->x + 3 * tr[2];
    const double *a = c->uv + 2 * tr[0], *b = c->uv + 2 * tr[1], *q = c->uv + 2 * tr[2];
    /* [Su Sv] = [B − A, C − A] M⁻¹ with M = [b − a, q − a] (uv edges as columns) */
    double m00 = b[0] - a[0], m01 = q[0] - a[0], m10 = b[1] - a[1], m11 = q[1] - a[1];
    double det = m00 * m11 - m01 * m10, i00 = m11 / det, i01 = -m01 / det, i10 = -m10 / det, i11 = m00 / det;
    for (int d = 0; d < 3; ++d) {
        double e1 = B[d] - A[d], e2 = C[d] - A[d];
        out->S[d] = l[0] * A[d] + l[1] * B[d] + l[2] * C[d];
        out->Su[d] = e1 * i00 + e2 * i10, out->Sv[d] = e1 * i01 + e2 * i11;
        out->Suu[d] = out->Suv[d] = out->Svv[d] = 0;
    }
}

double csi_surface_chart_area(const csi_surface_chart *c)
{
    return c->area;
}

void csi_surface_chart_bbox(const csi_surface_chart *c, double lo[3], double hi[3])
{
    v3_copy(c->lo, lo);
    v3_copy(c->hi, hi);
}
