/* Triangle meshes: checked copies of a definition, the hierarchy over the triangles and the
 * closest-point queries with the derivatives of the squared distance (design note in
 * cshell/trimesh.h). */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "geom/triangle.h"
#include "geom/trimesh_internal.h"
#include "geom/vec3.h"

/* Coordinates beyond this magnitude are refused: differences stay below 2e150 and squared
 * distances (three squares) below 1.2e301, finite. */
#define COORD_MAX 1e150
/* Twice a triangle's area must exceed DEGENERATE_REL ℓ² (ℓ its longest edge) and AREA_MIN. */
#define DEGENERATE_REL (64 * DBL_EPSILON)
#define AREA_MIN 1e-280

cs_trimesh_def cs_trimesh_def_default(void)
{
    return (cs_trimesh_def){.nvertices = 0, .vertices = NULL, .ntriangles = 0, .triangles = NULL, .uvs = NULL,
                            .drop_degenerate = false};
}

bool csi_trimesh_degenerate(const double a[3], const double b[3], const double c[3], double n[3], double *area2)
{
    const double *p[3] = {a, b, c};
    double e[3][3], len2[3];
    for (int k = 0; k < 3; ++k) { /* e[k]: the edge opposite corner k */
        v3_sub(p[(k + 2) % 3], p[(k + 1) % 3], e[k]);
        len2[k] = v3_dot(e[k], e[k]);
    }
    /* the cross product of the two shorter edges, at the corner opposite the longest one,
     * has the smallest rounding error; every cyclic choice has the orientation of
     * (b − a) × (c − a) */
    int k = len2[0] >= len2[1] ? (len2[0] >= len2[2] ? 0 : 2) : (len2[1] >= len2[2] ? 1 : 2);
    double u[3], w[3];
    v3_sub(p[(k + 1) % 3], p[k], u);
    v3_sub(p[(k + 2) % 3], p[k], w);
    v3_cross(u, w, n);
    double a2 = v3_norm(n);
    if (!(a2 > DEGENERATE_REL * len2[k]) || !(a2 >= AREA_MIN)) return true;
    /* The rounding error of the cross product, ε |u| |w|, is relative error ε / sin θ for a
     * thin triangle, in every direction. Along the longest edge (known to ε) it would tilt the
     * plane and put in-plane points at distance ε ℓ / sin θ; removing that component leaves
     * only a rotation about the edge, which moves the points over the triangle by ε ℓ at most. */
    v3_axpy(n, -v3_dot(n, e[k]) / len2[k], e[k], n);
    v3_normalize(n);
    *area2 = a2;
    return false;
}

static bool coord_ok(const double *x)
{
    for (int k = 0; k < 3; ++k)
        if (!(fabs(x[k]) <= COORD_MAX)) return false;
    return true;
}

bool csi_trimesh_check(const cs_trimesh_def *def, csi_trimesh_check_result *out)
{
    *out = (csi_trimesh_check_result){CSI_TRIMESH_FINE, -1, -1};
    if (!def || def->nvertices < 1 || def->ntriangles < 1 || !def->vertices || !def->triangles) {
        out->problem = CSI_TRIMESH_EMPTY;
        return false;
    }
    for (int64_t i = 0; i < def->nvertices; ++i) {
        if (!coord_ok(def->vertices + 3 * i)) {
            *out = (csi_trimesh_check_result){CSI_TRIMESH_BAD_VERTEX, i, -1};
            return false;
        }
        if (def->uvs && !cs_all_finite(def->uvs + 2 * i, 2)) {
            *out = (csi_trimesh_check_result){CSI_TRIMESH_BAD_UV, i, -1};
            return false;
        }
    }
    int64_t kept = 0;
    for (int64_t t = 0; t < def->ntriangles; ++t) {
        const int64_t *tri = def->triangles + 3 * t;
        for (int k = 0; k < 3; ++k)
            if (tri[k] < 0 || tri[k] >= def->nvertices) {
                *out = (csi_trimesh_check_result){CSI_TRIMESH_BAD_INDEX, t, tri[k]};
                return false;
            }
        double n[3], a2;
        const double *v = def->vertices;
        if (!csi_trimesh_degenerate(v + 3 * tri[0], v + 3 * tri[1], v + 3 * tri[2], n, &a2)) ++kept;
        else if (!def->drop_degenerate) {
            *out = (csi_trimesh_check_result){CSI_TRIMESH_DEGENERATE, t, -1};
            return false;
        }
    }
    if (kept == 0) {
        out->problem = CSI_TRIMESH_ALL_DROPPED;
        return false;
    }
    return true;
}

/* The library's wording of a problem. */
static cs_status report(const cs_trimesh_def *def, const csi_trimesh_check_result *r, cs_error *err)
{
    switch (r->problem) {
    case CSI_TRIMESH_FINE: break;
    case CSI_TRIMESH_EMPTY:
        if (!def) return cs_error_set(err, CS_ERR_INVALID, "trimesh: the definition is NULL");
        return cs_error_set(err, CS_ERR_INVALID, "trimesh: needs at least one vertex and one triangle (%lld vertices, %lld triangles)",
                            (long long)def->nvertices, (long long)def->ntriangles);
    case CSI_TRIMESH_BAD_VERTEX:
        return cs_error_set(err, CS_ERR_INVALID, "trimesh: vertex %lld has a coordinate that is not finite or beyond 1e150",
                            (long long)r->index);
    case CSI_TRIMESH_BAD_UV:
        return cs_error_set(err, CS_ERR_INVALID, "trimesh: vertex %lld has a texture coordinate that is not finite",
                            (long long)r->index);
    case CSI_TRIMESH_BAD_INDEX:
        return cs_error_set(err, CS_ERR_INVALID, "trimesh: triangle %lld refers to vertex %lld, out of range (%lld vertices)",
                            (long long)r->index, (long long)r->value, (long long)def->nvertices);
    case CSI_TRIMESH_DEGENERATE: {
        const int64_t *t = def->triangles + 3 * r->index;
        return cs_error_set(err, CS_ERR_INVALID, "trimesh: triangle %lld (vertices %lld, %lld, %lld) has zero area",
                            (long long)r->index, (long long)t[0], (long long)t[1], (long long)t[2]);
    }
    case CSI_TRIMESH_ALL_DROPPED:
        return cs_error_set(err, CS_ERR_INVALID, "trimesh: all %lld triangles have zero area", (long long)def->ntriangles);
    }
    return CS_OK;
}

cs_trimesh *cs_trimesh_create(const cs_trimesh_def *def, cs_error *err)
{
    csi_trimesh_check_result r;
    if (!csi_trimesh_check(def, &r)) {
        report(def, &r, err);
        return NULL;
    }
    cs_trimesh *m = cs_calloc(1, sizeof *m);
    size_t nv = (size_t)def->nvertices, nt = (size_t)def->ntriangles;
    double *boxes = NULL;
    if (!m) goto nomem;
    m->nv = def->nvertices;
    m->v = cs_malloc(3 * nv * sizeof *m->v);
    m->t = cs_malloc(3 * nt * sizeof *m->t);
    m->normal = cs_malloc(3 * nt * sizeof *m->normal);
    boxes = cs_malloc(6 * nt * sizeof *boxes);
    if (def->uvs) m->uv = cs_malloc(2 * nv * sizeof *m->uv);
    if (!m->v || !m->t || !m->normal || !boxes || (def->uvs && !m->uv)) goto nomem;
    memcpy(m->v, def->vertices, 3 * nv * sizeof *m->v);
    if (def->uvs) memcpy(m->uv, def->uvs, 2 * nv * sizeof *m->uv);
    for (size_t t = 0; t < nt; ++t) {
        const int64_t *tri = def->triangles + 3 * t;
        const double *a = m->v + 3 * tri[0], *b = m->v + 3 * tri[1], *c = m->v + 3 * tri[2];
        double *n = m->normal + 3 * m->nt, a2;
        if (csi_trimesh_degenerate(a, b, c, n, &a2)) {
            ++m->ndropped;
            continue;
        }
        double *bx = boxes + 6 * m->nt;
        for (int k = 0; k < 3; ++k) {
            bx[k] = fmin(a[k], fmin(b[k], c[k]));
            bx[3 + k] = fmax(a[k], fmax(b[k], c[k]));
        }
        memcpy(m->t + 3 * m->nt, tri, 3 * sizeof *tri);
        m->area += 0.5 * a2;
        ++m->nt;
    }
    if (csi_bvh_build(boxes, m->nt, CSI_BVH_SAH, &m->bvh, err) != CS_OK) goto fail;
    cs_free(boxes);
    memcpy(m->lo, m->bvh.nodes[0].lo, sizeof m->lo);
    memcpy(m->hi, m->bvh.nodes[0].hi, sizeof m->hi);
    return m;
nomem:
    cs_error_set(err, CS_ERR_NOMEM, "trimesh: out of memory (%lld vertices, %lld triangles)", (long long)nv,
                 (long long)nt);
fail:
    cs_free(boxes);
    cs_trimesh_destroy(&m);
    return NULL;
}

void cs_trimesh_destroy(cs_trimesh **mesh)
{
    if (!mesh || !*mesh) return;
    cs_trimesh *m = *mesh;
    cs_free(m->v), cs_free(m->t), cs_free(m->uv), cs_free(m->normal);
    csi_bvh_free(&m->bvh);
    cs_free(m);
    *mesh = NULL;
}

int64_t cs_trimesh_nvertices(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->nv; }
int64_t cs_trimesh_ntriangles(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->nt; }
int64_t cs_trimesh_ndropped(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->ndropped; }
const double *cs_trimesh_vertices(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->v; }
const int64_t *cs_trimesh_triangles(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->t; }
const double *cs_trimesh_uvs(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->uv; }
double cs_trimesh_area(const cs_trimesh *mesh) { CS_ASSERT(mesh); return mesh->area; }

void cs_trimesh_normal(const cs_trimesh *mesh, int64_t t, double n[3])
{
    CS_ASSERT(mesh && t >= 0 && t < mesh->nt && n);
    v3_copy(mesh->normal + 3 * t, n);
}

void cs_trimesh_bbox(const cs_trimesh *mesh, double lo[3], double hi[3])
{
    CS_ASSERT(mesh && lo && hi);
    v3_copy(mesh->lo, lo), v3_copy(mesh->hi, hi);
}

double cs_trimesh_diagonal(const cs_trimesh *mesh)
{
    CS_ASSERT(mesh);
    double d[3];
    v3_sub(mesh->hi, mesh->lo, d);
    return v3_norm(d);
}

/* ---- closest points -------------------------------------------------------------------- */

typedef struct query {
    const cs_trimesh *m;
    const double *x;
    csi_triangle_point best;
    int64_t triangle;
} query;

static double visit(void *ctx, int64_t t, double best)
{
    query *q = ctx;
    const cs_trimesh *m = q->m;
    const int64_t *tri = m->t + 3 * t;
    const double *const v[3] = {m->v + 3 * tri[0], m->v + 3 * tri[1], m->v + 3 * tri[2]};
    /* (no early exit on the distance to the plane: rounded, it may exceed the distance to an
     * edge or a corner of the triangle, and a corner of the mesh would be missed by 1e-17) */
    csi_triangle_point p;
    csi_triangle_closest(v, m->normal + 3 * t, q->x, &p);
    if (p.sqdist < best) q->best = p, q->triangle = t;
    return p.sqdist;
}

/* Hessian of ½‖x − p(x)‖² on a flat feature: x − p is the component of x − (a point of the
 * feature) orthogonal to the feature's directions, so its Jacobian is the projector onto the
 * orthogonal complement: n nᵀ (face), I − e eᵀ (edge along unit e), I (vertex). */
static void feature_hessian(const cs_trimesh *m, const cs_trimesh_hit *h, double H[9])
{
    memset(H, 0, 9 * sizeof *H);
    if (h->feature == CS_TRIMESH_FACE) {
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) H[3 * i + j] = h->normal[i] * h->normal[j];
        return;
    }
    H[0] = H[4] = H[8] = 1;
    if (h->feature == CS_TRIMESH_EDGE) {
        const int64_t *tri = m->t + 3 * h->triangle;
        double e[3];
        v3_sub(m->v + 3 * tri[(h->local + 1) % 3], m->v + 3 * tri[h->local], e);
        v3_normalize(e);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) H[3 * i + j] -= e[i] * e[j];
    }
}

/* The query itself (x checked by the caller). */
static void closest(const cs_trimesh *mesh, const double x[3], cs_trimesh_hit *hit)
{
    query q = {.m = mesh, .x = x, .triangle = -1};
    csi_bvh_nearest(&mesh->bvh, x, INFINITY, visit, &q, NULL, NULL);
    CS_ASSERT(q.triangle >= 0); /* finite distances: the first leaf reached records one */
    v3_copy(q.best.point, hit->point);
    hit->sqdist = q.best.sqdist;
    hit->triangle = q.triangle;
    memcpy(hit->bary, q.best.bary, sizeof hit->bary);
    hit->feature = q.best.feature;
    hit->local = q.best.local;
    hit->vertex = q.best.feature == CS_TRIMESH_VERTEX ? mesh->t[3 * q.triangle + q.best.local] : -1;
    v3_copy(mesh->normal + 3 * q.triangle, hit->normal);
    feature_hessian(mesh, hit, hit->hessian);
}

static cs_status bad_point(const double x[3], int64_t i, cs_error *err)
{
    char which[32] = "";
    if (i >= 0) snprintf(which, sizeof which, " %lld", (long long)i);
    return cs_error_set(err, CS_ERR_INVALID, "trimesh: query point%s (%g, %g, %g) is not finite or beyond 1e150", which,
                        x[0], x[1], x[2]);
}

cs_status cs_trimesh_closest(const cs_trimesh *mesh, const double x[3], cs_trimesh_hit *hit, cs_error *err)
{
    CS_ASSERT(mesh && x && hit);
    if (!coord_ok(x)) return bad_point(x, -1, err);
    closest(mesh, x, hit);
    return CS_OK;
}

cs_status cs_trimesh_closest_batch(const cs_trimesh *mesh, int64_t n, const double *x, cs_trimesh_hit *hits,
                                   cs_error *err)
{
    CS_ASSERT(mesh && n >= 0 && (n == 0 || (x && hits)));
    for (int64_t i = 0; i < n; ++i)
        if (!coord_ok(x + 3 * i)) return bad_point(x + 3 * i, i, err);
    for (int64_t i = 0; i < n; ++i) closest(mesh, x + 3 * i, hits + i);
    return CS_OK;
}
