/* cshell — planar maps of layouts (thesis §4.5): Möbius transforms through the sphere,
 * Gaussian RBF points, harmonic maps onto a polygon (Eck et al. 1995; Floater 2003), Boundary
 * First Flattening (Sawhney & Crane 2017), and the edit list. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/sparse.h"
#include "design/planar_map.h"

/* LAPACK (linked by the build) for the non-symmetric mean-value system. */
extern void dgesv_(const int *n, const int *nrhs, double *a, const int *lda, int *ipiv, double *b, const int *ldb,
                   int *info);

cs_mobius_def cs_mobius_def_default(void)
{
    cs_mobius_def d = {{0, 0}, 0.0, 1.0, 0.0, 0.0};
    return d;
}

cs_status cs_mobius_map(const cs_mobius_def *def, int64_t n, const double *in, double *out, cs_error *err)
{
    if (!def || (n > 0 && (!in || !out))) return cs_error_set(err, CS_ERR_INVALID, "mobius: NULL argument");
    double v[6] = {def->centre[0], def->centre[1], def->height, def->radius, def->rot_x, def->rot_y};
    if (!cs_all_finite(v, 6) || !(def->radius > 0))
        return cs_error_set(err, CS_ERR_INVALID, "mobius: parameters must be finite with radius > 0");
    const double R = def->radius, Nz = def->height + R; /* north pole N = (c, h + R) */
    if (fabs(Nz) < 1e-12 * R) return cs_error_set(err, CS_ERR_INVALID, "mobius: the projection pole lies in the plane");
    /* rotation Q = Ry(b) Rx(a) about the sphere centre */
    double ca = cos(def->rot_x), sa = sin(def->rot_x), cb = cos(def->rot_y), sb = sin(def->rot_y);
    double Q[3][3] = {{cb, sb * sa, sb * ca}, {0, ca, -sa}, {-sb, cb * sa, cb * ca}};
    for (int64_t i = 0; i < n; ++i) {
        /* inverse stereographic projection: X = N + t (P - N), |X - C| = R */
        double d[3] = {in[2 * i] - def->centre[0], in[2 * i + 1] - def->centre[1], -Nz};
        double dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], t = -2 * R * d[2] / dd;
        double X[3] = {t * d[0], t * d[1], R + t * d[2]}; /* X - C */
        double Y[3];
        for (int r = 0; r < 3; ++r) Y[r] = Q[r][0] * X[0] + Q[r][1] * X[1] + Q[r][2] * X[2];
        /* projection back from N: N + s (Y + C - N), z = 0 */
        double dz = Y[2] - R;
        if (fabs(dz) < 1e-14 * R) return cs_error_set(err, CS_ERR_NUMERIC, "mobius: point %lld maps to infinity", (long long)i);
        double s = -Nz / dz;
        out[2 * i] = def->centre[0] + s * Y[0], out[2 * i + 1] = def->centre[1] + s * Y[1];
    }
    return CS_OK;
}

void cs_rbf_map(int64_t np, const cs_rbf_point *pts, int64_t n, const double *in, double *out)
{
    for (int64_t i = 0; i < n; ++i) {
        double x = in[2 * i], y = in[2 * i + 1], dx = 0, dy = 0;
        for (int64_t p = 0; p < np; ++p) {
            double ex = x - pts[p].centre[0], ey = y - pts[p].centre[1], r = hypot(ex, ey);
            if (r == 0) continue;
            double a = pts[p].strength * exp(-r * r / (pts[p].extent * pts[p].extent)) / r;
            dx += a * ex, dy += a * ey;
        }
        out[2 * i] = x + dx, out[2 * i + 1] = y + dy;
    }
}

/* ---------------------------------------------------------------------------------- */
/* Triangle meshes */

typedef struct half_edge {
    int64_t a, b; /* directed edge a→b of a CCW triangle */
} half_edge;
static int half_edge_cmp(const void *x, const void *y)
{
    const half_edge *p = x, *q = y;
    int64_t pa = p->a < p->b ? p->a : p->b, pb = p->a < p->b ? p->b : p->a;
    int64_t qa = q->a < q->b ? q->a : q->b, qb = q->a < q->b ? q->b : q->a;
    return pa != qa ? (pa < qa ? -1 : 1) : (pb != qb ? (pb < qb ? -1 : 1) : 0);
}

int64_t cs_mesh_boundary_loop(int64_t nv, int64_t ntri, const int64_t *tri, int64_t *loop)
{
    /* boundary half-edges: those whose undirected edge appears once (sorted edge list);
     * next[a] = b for each, then follow the chain from one of them */
    int64_t *next = cs_malloc(sizeof(int64_t) * (size_t)(nv > 0 ? nv : 1));
    half_edge *he = cs_malloc(sizeof(half_edge) * 3 * (size_t)(ntri > 0 ? ntri : 1));
    int64_t nb = 0, start = -1;
    if (!next || !he) { nb = -2; goto done; }
    for (int64_t v = 0; v < nv; ++v) next[v] = -1;
    for (int64_t t = 0; t < ntri; ++t)
        for (int e = 0; e < 3; ++e) he[3 * t + e].a = tri[3 * t + e], he[3 * t + e].b = tri[3 * t + (e + 1) % 3];
    qsort(he, 3 * (size_t)ntri, sizeof(half_edge), half_edge_cmp);
    for (int64_t i = 0; i < 3 * ntri;) {
        int64_t j = i + 1;
        while (j < 3 * ntri && half_edge_cmp(he + i, he + j) == 0) ++j;
        if (j - i > 2) { nb = -1; goto done; } /* non-manifold edge */
        if (j - i == 1) {
            if (next[he[i].a] >= 0) { nb = -1; goto done; } /* not a simple loop */
            next[he[i].a] = he[i].b, ++nb, start = start < 0 ? he[i].a : start;
        }
        i = j;
    }
    if (nb < 3) { nb = -1; goto done; }
    int64_t v = start, len = 0;
    do {
        if (len >= nb || v < 0) { len = -1; break; }
        loop[len++] = v, v = next[v];
    } while (v != start);
    nb = len == nb ? len : -1;
done:
    cs_free(next), cs_free(he);
    return nb;
}

typedef struct mesh {
    int64_t nv, ntri;
    int dim;             /* 2: a planar mesh (positively oriented triangles); 3: a surface in space */
    const double *xy;    /* dim coordinates per vertex */
    const int64_t *tri;
    int64_t nb, *loop;   /* boundary loop */
    int64_t *var;        /* interior vertex → unknown index, else -1 */
    int64_t nint;
    bool *used;
} mesh;

static void mesh_free(mesh *m)
{
    cs_free(m->loop), cs_free(m->var), cs_free(m->used);
}

static cs_status mesh_build_dim(int64_t nv, const double *xy, int dim, int64_t ntri, const int64_t *tri, mesh *m,
                                cs_error *err)
{
    memset(m, 0, sizeof *m);
    if (nv < 3 || ntri < 1 || !xy || !tri) return cs_error_set(err, CS_ERR_INVALID, "map: needs a triangulated mesh");
    if (!cs_all_finite(xy, (size_t)dim * (size_t)nv)) return cs_error_set(err, CS_ERR_INVALID, "map: positions not finite");
    m->nv = nv, m->ntri = ntri, m->dim = dim, m->xy = xy, m->tri = tri;
    m->loop = cs_malloc(sizeof(int64_t) * (size_t)nv), m->var = cs_malloc(sizeof(int64_t) * (size_t)nv);
    m->used = cs_calloc((size_t)nv, sizeof(bool));
    if (!m->loop || !m->var || !m->used) return mesh_free(m), cs_error_set(err, CS_ERR_NOMEM, "map: out of memory");
    for (int64_t t = 0; t < ntri; ++t) {
        for (int e = 0; e < 3; ++e) {
            if (tri[3 * t + e] < 0 || tri[3 * t + e] >= nv)
                return mesh_free(m), cs_error_set(err, CS_ERR_INVALID, "map: triangle %lld: vertex out of range", (long long)t);
            m->used[tri[3 * t + e]] = true;
        }
        if (dim != 2) continue; /* a surface in space has no orientation to check against */
        const double *a = xy + 2 * tri[3 * t], *b = xy + 2 * tri[3 * t + 1], *c = xy + 2 * tri[3 * t + 2];
        if ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) <= 0)
            return mesh_free(m), cs_error_set(err, CS_ERR_INVALID, "map: triangle %lld is not positively oriented", (long long)t);
    }
    m->nb = cs_mesh_boundary_loop(nv, ntri, tri, m->loop);
    if (m->nb == -2) return mesh_free(m), cs_error_set(err, CS_ERR_NOMEM, "map: out of memory");
    if (m->nb < 0) return mesh_free(m), cs_error_set(err, CS_ERR_INVALID, "map: the mesh is not a disk (one boundary loop)");
    for (int64_t v = 0; v < nv; ++v) m->var[v] = -1;
    for (int64_t j = 0; j < m->nb; ++j) m->var[m->loop[j]] = -2;
    for (int64_t v = 0; v < nv; ++v)
        if (m->used[v] && m->var[v] == -1) m->var[v] = m->nint++;
        else if (m->var[v] == -2) m->var[v] = -1;
    return CS_OK;
}

static cs_status mesh_build(int64_t nv, const double *xy, int64_t ntri, const int64_t *tri, mesh *m, cs_error *err)
{
    return mesh_build_dim(nv, xy, 2, ntri, tri, m, err);
}

/* Angle at corner e of triangle t (signed in the plane, in (0, π) in space). */
static double corner_angle(const mesh *m, int64_t t, int e)
{
    int d = m->dim;
    const double *o = m->xy + d * m->tri[3 * t + e], *a = m->xy + d * m->tri[3 * t + (e + 1) % 3],
                 *b = m->xy + d * m->tri[3 * t + (e + 2) % 3];
    double u[3] = {a[0] - o[0], a[1] - o[1], d == 3 ? a[2] - o[2] : 0};
    double w[3] = {b[0] - o[0], b[1] - o[1], d == 3 ? b[2] - o[2] : 0};
    double cz = u[0] * w[1] - u[1] * w[0], dot = u[0] * w[0] + u[1] * w[1] + u[2] * w[2];
    if (d == 2) return atan2(cz, dot);
    double cx = u[1] * w[2] - u[2] * w[1], cy = u[2] * w[0] - u[0] * w[2];
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), dot);
}

/* Cotangent Laplacian on the interior unknowns (Eck et al. 1995; w_ij = (cot α + cot β)/2),
 * factored; wb (3 ntri) receives the half-cotangent weight of each triangle edge e (opposite
 * corner e + 2, edge from corner e to e + 1). */
static cs_status cotan_factor(const mesh *m, double *wb, cs_sparse **A, cs_cholesky **F, cs_error *err)
{
    *A = NULL, *F = NULL;
    for (int64_t t = 0; t < m->ntri; ++t)
        for (int e = 0; e < 3; ++e) {
            wb[3 * t + e] = 0.5 / tan(corner_angle(m, t, (e + 2) % 3));
            /* in space: clamped positive, a convex-combination map, one-to-one onto a convex
             * boundary (Floater 2003) where an obtuse triangle's cotangent would break it */
            if (m->dim == 3 && !(wb[3 * t + e] > 1e-6)) wb[3 * t + e] = 1e-6;
        }
    if (m->nint == 0) return CS_OK;
    int64_t *r = cs_malloc(sizeof(int64_t) * 3 * (size_t)m->ntri), *c = cs_malloc(sizeof(int64_t) * 3 * (size_t)m->ntri), k = 0;
    if (!r || !c) return cs_free(r), cs_free(c), cs_error_set(err, CS_ERR_NOMEM, "map: out of memory");
    for (int64_t t = 0; t < m->ntri; ++t)
        for (int e = 0; e < 3; ++e) {
            int64_t a = m->var[m->tri[3 * t + e]], b = m->var[m->tri[3 * t + (e + 1) % 3]];
            if (a >= 0 && b >= 0) r[k] = a, c[k] = b, ++k;
        }
    *A = cs_sparse_create(m->nint, k, r, c, err);
    cs_free(r), cs_free(c);
    if (!*A) return err ? err->status : CS_ERR_NOMEM;
    for (int64_t t = 0; t < m->ntri; ++t)
        for (int e = 0; e < 3; ++e) {
            int64_t a = m->var[m->tri[3 * t + e]], b = m->var[m->tri[3 * t + (e + 1) % 3]];
            double w = wb[3 * t + e];
            if (a >= 0) cs_sparse_add(*A, a, a, w);
            if (b >= 0) cs_sparse_add(*A, b, b, w);
            if (a >= 0 && b >= 0) cs_sparse_add(*A, a, b, -w);
        }
    cs_cholesky_def cd = cs_cholesky_def_default();
    *F = cs_cholesky_create(&cd, err);
    if (!*F) return cs_sparse_destroy(A), err ? err->status : CS_ERR_NOMEM;
    cs_status st = cs_cholesky_factor(*F, *A, 0.0, err);
    if (st == CS_NOT_POSDEF) st = cs_error_set(err, CS_ERR_NUMERIC, "map: cotangent Laplacian not positive definite (obtuse mesh)");
    if (st != CS_OK) cs_cholesky_destroy(F), cs_sparse_destroy(A);
    return st;
}

/* Harmonic extension with the factored cotangent Laplacian: out holds the boundary values of
 * the ncomp components (stride ncomp per vertex); interior values are solved for. */
static cs_status cotan_extend(const mesh *m, const double *wb, cs_cholesky *F, int ncomp, double *out, cs_error *err)
{
    if (m->nint == 0) return CS_OK;
    double *b = cs_malloc(sizeof(double) * (size_t)m->nint);
    if (!b) return cs_error_set(err, CS_ERR_NOMEM, "map: out of memory");
    cs_status st = CS_OK;
    for (int comp = 0; comp < ncomp && st == CS_OK; ++comp) {
        memset(b, 0, sizeof(double) * (size_t)m->nint);
        for (int64_t t = 0; t < m->ntri; ++t)
            for (int e = 0; e < 3; ++e) {
                int64_t va = m->tri[3 * t + e], vb = m->tri[3 * t + (e + 1) % 3];
                int64_t a = m->var[va], bb = m->var[vb];
                if (a >= 0 && bb < 0) b[a] += wb[3 * t + e] * out[ncomp * vb + comp];
                if (bb >= 0 && a < 0) b[bb] += wb[3 * t + e] * out[ncomp * va + comp];
            }
        st = cs_cholesky_solve(F, b, b, err);
        for (int64_t v = 0; v < m->nv && st == CS_OK; ++v)
            if (m->var[v] >= 0) out[ncomp * v + comp] = b[m->var[v]];
    }
    cs_free(b);
    return st;
}

cs_status cs_harmonic_map(int64_t nv, const double *xy, int64_t ntri, const int64_t *tri, int64_t npoly,
                          const double *poly, cs_harmonic_weights wk, double *out, cs_error *err)
{
    if (!out || !poly || npoly < 3) return cs_error_set(err, CS_ERR_INVALID, "harmonic: needs a polygon of >= 3 vertices");
    if (!cs_all_finite(poly, 2 * (size_t)npoly)) return cs_error_set(err, CS_ERR_INVALID, "harmonic: polygon not finite");
    double area = 0, per = 0;
    for (int64_t i = 0; i < npoly; ++i) {
        const double *a = poly + 2 * i, *b = poly + 2 * ((i + 1) % npoly);
        area += a[0] * b[1] - a[1] * b[0], per += hypot(b[0] - a[0], b[1] - a[1]);
    }
    if (!(area > 0)) return cs_error_set(err, CS_ERR_INVALID, "harmonic: the polygon must be counter-clockwise");
    mesh m;
    cs_status st = mesh_build(nv, xy, ntri, tri, &m, err);
    if (st != CS_OK) return st;
    memcpy(out, xy, sizeof(double) * 2 * (size_t)nv);
    /* boundary start: the loop vertex nearest to poly[0] */
    double best = 1e300;
    int64_t j0 = 0;
    for (int64_t j = 0; j < m.nb; ++j) {
        double d = hypot(xy[2 * m.loop[j]] - poly[0], xy[2 * m.loop[j] + 1] - poly[1]);
        if (d < best) best = d, j0 = j;
    }
    double lb = 0;
    for (int64_t j = 0; j < m.nb; ++j) {
        const double *a = xy + 2 * m.loop[j], *b = xy + 2 * m.loop[(j + 1) % m.nb];
        lb += hypot(b[0] - a[0], b[1] - a[1]);
    }
    double s = 0; /* arc length along the mesh boundary from loop[j0] */
    int64_t edge = 0;
    double edge_start = 0;
    for (int64_t jj = 0; jj < m.nb; ++jj) {
        int64_t v = m.loop[(j0 + jj) % m.nb], vn = m.loop[(j0 + jj + 1) % m.nb];
        double target = s / lb * per;
        for (;;) {
            const double *a = poly + 2 * (edge % npoly), *b = poly + 2 * ((edge + 1) % npoly);
            double le = hypot(b[0] - a[0], b[1] - a[1]);
            if (target <= edge_start + le || edge >= npoly - 1) {
                double f = le > 0 ? (target - edge_start) / le : 0;
                f = f < 0 ? 0 : (f > 1 ? 1 : f);
                out[2 * v] = a[0] + f * (b[0] - a[0]), out[2 * v + 1] = a[1] + f * (b[1] - a[1]);
                break;
            }
            edge_start += le, ++edge;
        }
        s += hypot(xy[2 * vn] - xy[2 * v], xy[2 * vn + 1] - xy[2 * v + 1]);
    }
    if (m.nint == 0) return mesh_free(&m), CS_OK;
    if (wk == CS_HARMONIC_COTAN) {
        double *wb = cs_malloc(sizeof(double) * 3 * (size_t)ntri);
        cs_sparse *A = NULL;
        cs_cholesky *F = NULL;
        st = wb ? cotan_factor(&m, wb, &A, &F, err) : cs_error_set(err, CS_ERR_NOMEM, "harmonic: out of memory");
        if (st == CS_OK) st = cotan_extend(&m, wb, F, 2, out, err);
        cs_free(wb), cs_cholesky_destroy(&F), cs_sparse_destroy(&A);
    } else {
        /* Floater 2003 mean value weights w_ij = (tan(δ_ij/2) + tan(γ_ij/2)) / |x_j - x_i|, the
         * angles at x_i beside edge ij; not symmetric, so a dense LU (LAPACK) */
        int n = (int)m.nint, nrhs = 2, info = 0;
        if (m.nint > 3000) st = cs_error_set(err, CS_ERR_INVALID, "harmonic: mean value weights limited to 3000 interior nodes");
        double *A = st == CS_OK ? cs_calloc((size_t)n * (size_t)n, sizeof(double)) : NULL;
        double *B = st == CS_OK ? cs_calloc(2 * (size_t)n, sizeof(double)) : NULL;
        int *piv = st == CS_OK ? cs_malloc(sizeof(int) * (size_t)n) : NULL;
        if (st == CS_OK && (!A || !B || !piv)) st = cs_error_set(err, CS_ERR_NOMEM, "harmonic: out of memory");
        for (int64_t t = 0; t < ntri && st == CS_OK; ++t)
            for (int e = 0; e < 3; ++e) {
                int64_t vi = tri[3 * t + e], i = m.var[vi];
                if (i < 0) continue;
                double ang = corner_angle(&m, t, e), th = tan(0.5 * ang);
                for (int o = 1; o <= 2; ++o) { /* the two edges at corner e, each gets tan(angle/2) */
                    int64_t vj = tri[3 * t + (e + o) % 3];
                    double w = th / hypot(xy[2 * vj] - xy[2 * vi], xy[2 * vj + 1] - xy[2 * vi + 1]);
                    A[(size_t)i * (size_t)n + (size_t)i] += w;
                    int64_t j = m.var[vj];
                    if (j >= 0) A[(size_t)j * (size_t)n + (size_t)i] -= w; /* column-major (j col, i row) */
                    else B[i] += w * out[2 * vj], B[n + i] += w * out[2 * vj + 1];
                }
            }
        if (st == CS_OK) {
            dgesv_(&n, &nrhs, A, &n, piv, B, &n, &info);
            if (info != 0) st = cs_error_set(err, CS_ERR_NUMERIC, "harmonic: singular mean value system (info %d)", info);
        }
        for (int64_t v = 0; v < nv && st == CS_OK; ++v)
            if (m.var[v] >= 0) out[2 * v] = B[m.var[v]], out[2 * v + 1] = B[n + m.var[v]];
        cs_free(A), cs_free(B), cs_free(piv);
    }
    mesh_free(&m);
    return st;
}

/* The boundary split at its four corners (the boundary vertices extreme along −x−y, x−y, x+y,
 * −x+y, in the loop's order from the first), each piece by arc length onto a side of the unit
 * square; when the four are not distinct, quarters of the arc length. False when out of memory. */
static bool square_boundary(const mesh *m, double *uv)
{
    const double *x = m->xy;
    int64_t nb = m->nb, corner[4] = {0, 0, 0, 0};
    static const double dir[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    for (int k = 0; k < 4; ++k)
        for (int64_t j = 1; j < nb; ++j) {
            const double *p = x + 3 * m->loop[j], *q = x + 3 * m->loop[corner[k]];
            if (dir[k][0] * p[0] + dir[k][1] * p[1] > dir[k][0] * q[0] + dir[k][1] * q[1]) corner[k] = j;
        }
    double *s = cs_malloc(sizeof(double) * (size_t)(nb + 1));
    if (!s) return false;
    int64_t j0 = corner[0];
    s[0] = 0; /* arc length along the loop from corner 0 */
    for (int64_t jj = 0; jj < nb; ++jj) {
        const double *a = x + 3 * m->loop[(j0 + jj) % nb], *b = x + 3 * m->loop[(j0 + jj + 1) % nb];
        s[jj + 1] = s[jj] + sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
    }
    int64_t at[5] = {0, 0, 0, 0, nb}; /* the corners' places along the loop from corner 0 */
    for (int k = 1; k < 4; ++k) at[k] = (corner[k] - j0 + nb) % nb;
    bool ok = at[1] > 0 && at[1] < at[2] && at[2] < at[3];
    if (!ok) /* quarters */
        for (int k = 1; k < 4; ++k) {
            at[k] = at[k - 1];
            while (at[k] < nb && s[at[k]] < 0.25 * k * s[nb]) ++at[k];
        }
    static const double sq[5][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0, 0}};
    for (int k = 0; k < 4; ++k)
        for (int64_t jj = at[k]; jj < at[k + 1]; ++jj) {
            double len = s[at[k + 1]] - s[at[k]], f = len > 0 ? (s[jj] - s[at[k]]) / len : 0;
            int64_t v = m->loop[(j0 + jj) % nb];
            uv[2 * v] = sq[k][0] + f * (sq[k + 1][0] - sq[k][0]), uv[2 * v + 1] = sq[k][1] + f * (sq[k + 1][1] - sq[k][1]);
        }
    cs_free(s);
    return true;
}

cs_status cs_mesh_square_chart(int64_t nv, const double *x, int64_t ntri, const int64_t *tri, double *uv, cs_error *err)
{
    if (!uv) return cs_error_set(err, CS_ERR_INVALID, "chart: NULL output");
    mesh m;
    cs_status st = mesh_build_dim(nv, x, 3, ntri, tri, &m, err);
    if (st != CS_OK) return st;
    if (m.nb < 4) return mesh_free(&m), cs_error_set(err, CS_ERR_INVALID, "chart: the boundary has fewer than 4 vertices");
    memset(uv, 0, sizeof(double) * 2 * (size_t)nv);
    if (!square_boundary(&m, uv)) return mesh_free(&m), cs_error_set(err, CS_ERR_NOMEM, "chart: out of memory");
    double *wb = cs_malloc(sizeof(double) * 3 * (size_t)ntri);
    cs_sparse *A = NULL;
    cs_cholesky *F = NULL;
    st = wb ? cotan_factor(&m, wb, &A, &F, err) : cs_error_set(err, CS_ERR_NOMEM, "chart: out of memory");
    if (st == CS_OK) st = cotan_extend(&m, wb, F, 2, uv, err);
    cs_free(wb), cs_cholesky_destroy(&F), cs_sparse_destroy(&A);
    mesh_free(&m);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Boundary First Flattening (Sawhney & Crane 2017) of a planar disk (Gaussian curvature 0):
 * u harmonic (Yamabe with K = K̃ = 0, §3), Dirichlet u_B → κ̃ = k + (L u)_B (discrete
 * Dirichlet-to-Neumann: (L u)_i ≈ ∫ φ_i ∂u/∂n, L the positive cotangent Laplacian, k_i = π - Σ angles),
 * or Neumann κ̃ →
 * u; boundary curve from l̃ = e^{(u_i+u_j)/2} l and the cumulative turning angles, closed by the
 * minimal change of lengths in the l⁻¹-weighted norm (§4.2, eq. 10); harmonic extension of both
 * coordinates (§4.3, the "harmonic extension" variant). */
cs_status cs_bff_map(int64_t nv, const double *xy, int64_t ntri, const int64_t *tri, cs_bff_target target,
                     const double *value, double *out, cs_error *err)
{
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "bff: NULL output");
    mesh m;
    cs_status st = mesh_build(nv, xy, ntri, tri, &m, err);
    if (st != CS_OK) return st;
    const int64_t nb = m.nb;
    double *wb = cs_malloc(sizeof(double) * 3 * (size_t)ntri), *k = cs_calloc((size_t)nv, sizeof(double));
    double *u = cs_calloc((size_t)nv, sizeof(double)), *kt = cs_calloc((size_t)nv, sizeof(double));
    double *Lu = cs_calloc((size_t)nv, sizeof(double)), *l = cs_malloc(sizeof(double) * (size_t)nb);
    double *lt = cs_malloc(sizeof(double) * (size_t)nb), *T = cs_malloc(sizeof(double) * 2 * (size_t)nb);
    cs_sparse *A = NULL, *AN = NULL;
    cs_cholesky *F = NULL, *FN = NULL;
    if (!wb || !k || !u || !kt || !Lu || !l || !lt || !T) st = cs_error_set(err, CS_ERR_NOMEM, "bff: out of memory");
    if (st == CS_OK) st = cotan_factor(&m, wb, &A, &F, err);
    if (st != CS_OK) goto done;
    for (int64_t v = 0; v < nv; ++v) k[v] = CS_PI;
    for (int64_t t = 0; t < ntri; ++t)
        for (int e = 0; e < 3; ++e) k[tri[3 * t + e]] -= corner_angle(&m, t, e);
    for (int64_t j = 0; j < nb; ++j) {
        const double *a = xy + 2 * m.loop[j], *b = xy + 2 * m.loop[(j + 1) % nb];
        l[j] = hypot(b[0] - a[0], b[1] - a[1]);
    }
    if (value && !cs_all_finite(value, (size_t)nv)) { st = cs_error_set(err, CS_ERR_INVALID, "bff: target not finite"); goto done; }
    if (target == CS_BFF_SCALE) {
        for (int64_t j = 0; j < nb; ++j) u[m.loop[j]] = value ? value[m.loop[j]] : 0.0;
        st = cotan_extend(&m, wb, F, 1, u, err);
        if (st != CS_OK) goto done;
        for (int64_t t = 0; t < ntri; ++t) /* Lu = Σ w (u_i - u_j) */
            for (int e = 0; e < 3; ++e) {
                int64_t a = tri[3 * t + e], b = tri[3 * t + (e + 1) % 3];
                double w = wb[3 * t + e];
                Lu[a] += w * (u[a] - u[b]), Lu[b] += w * (u[b] - u[a]);
            }
        for (int64_t j = 0; j < nb; ++j) kt[m.loop[j]] = k[m.loop[j]] + Lu[m.loop[j]];
    } else {
        double per = 0, sum = 0;
        for (int64_t j = 0; j < nb; ++j) per += l[j];
        for (int64_t j = 0; j < nb; ++j) {
            int64_t v = m.loop[j];
            kt[v] = value ? value[v] : 2 * CS_PI * 0.5 * (l[j] + l[(j + nb - 1) % nb]) / per;
            sum += kt[v];
        }
        if (fabs(sum - 2 * CS_PI) > 1e-8) { st = cs_error_set(err, CS_ERR_INVALID, "bff: target curvature sums to %.17g, not 2π", sum); goto done; }
        /* Neumann problem L u = [0; κ̃ - k], u = 0 at loop[0] (the constant), all other used
         * vertices unknowns */
        int64_t *var = cs_malloc(sizeof(int64_t) * (size_t)nv), nvar = 0;
        int64_t *r = cs_malloc(sizeof(int64_t) * 3 * (size_t)ntri), *c = cs_malloc(sizeof(int64_t) * 3 * (size_t)ntri), q = 0;
        double *b = cs_calloc((size_t)nv, sizeof(double));
        if (!var || !r || !c || !b) st = cs_error_set(err, CS_ERR_NOMEM, "bff: out of memory");
        for (int64_t v = 0; v < nv && st == CS_OK; ++v) var[v] = (m.used[v] && v != m.loop[0]) ? nvar++ : -1;
        for (int64_t t = 0; t < ntri && st == CS_OK; ++t)
            for (int e = 0; e < 3; ++e) {
                int64_t a = var[tri[3 * t + e]], bb = var[tri[3 * t + (e + 1) % 3]];
                if (a >= 0 && bb >= 0) r[q] = a, c[q] = bb, ++q;
            }
        if (st == CS_OK && !(AN = cs_sparse_create(nvar, q, r, c, err))) st = err ? err->status : CS_ERR_NOMEM;
        for (int64_t t = 0; t < ntri && st == CS_OK; ++t)
            for (int e = 0; e < 3; ++e) {
                int64_t a = var[tri[3 * t + e]], bb = var[tri[3 * t + (e + 1) % 3]];
                double w = wb[3 * t + e];
                if (a >= 0) cs_sparse_add(AN, a, a, w);
                if (bb >= 0) cs_sparse_add(AN, bb, bb, w);
                if (a >= 0 && bb >= 0) cs_sparse_add(AN, a, bb, -w);
            }
        cs_cholesky_def cd = cs_cholesky_def_default();
        if (st == CS_OK && !(FN = cs_cholesky_create(&cd, err))) st = err ? err->status : CS_ERR_NOMEM;
        if (st == CS_OK && (st = cs_cholesky_factor(FN, AN, 0.0, err)) == CS_NOT_POSDEF)
            st = cs_error_set(err, CS_ERR_NUMERIC, "bff: Neumann system not positive definite");
        /* the disk (value NULL): κ̃ proportional to the dual boundary lengths of the result,
         * a fixed-point iteration from the input lengths (Sawhney & Crane 2017, §5 "disk") */
        for (int it = 0; it < (value ? 1 : 30) && st == CS_OK; ++it) {
            if (it > 0) {
                double pt = 0;
                for (int64_t j = 0; j < nb; ++j) lt[j] = exp(0.5 * (u[m.loop[j]] + u[m.loop[(j + 1) % nb]])) * l[j], pt += lt[j];
                for (int64_t j = 0; j < nb; ++j) kt[m.loop[j]] = 2 * CS_PI * 0.5 * (lt[j] + lt[(j + nb - 1) % nb]) / pt;
            }
            memset(b, 0, sizeof(double) * (size_t)nv);
            for (int64_t j = 0; j < nb; ++j)
                if (var[m.loop[j]] >= 0) b[var[m.loop[j]]] = kt[m.loop[j]] - k[m.loop[j]];
            st = cs_cholesky_solve(FN, b, b, err);
            for (int64_t v = 0; v < nv && st == CS_OK; ++v) u[v] = var[v] >= 0 ? b[var[v]] : 0.0;
        }
        cs_free(var), cs_free(r), cs_free(c), cs_free(b);
        if (st != CS_OK) goto done;
    }
    {
        /* boundary curve: tangent of edge j turns by κ̃ at loop[j] (edge 0 keeps its input direction) */
        const double *p0 = xy + 2 * m.loop[0], *p1 = xy + 2 * m.loop[1 % nb];
        double phi = atan2(p1[1] - p0[1], p1[0] - p0[0]);
        double M2[3] = {0, 0, 0}, tl[2] = {0, 0};
        for (int64_t j = 0; j < nb; ++j) {
            if (j > 0) phi += kt[m.loop[j]];
            T[2 * j] = cos(phi), T[2 * j + 1] = sin(phi);
            lt[j] = exp(0.5 * (u[m.loop[j]] + u[m.loop[(j + 1) % nb]])) * l[j];
            M2[0] += l[j] * T[2 * j] * T[2 * j], M2[1] += l[j] * T[2 * j] * T[2 * j + 1], M2[2] += l[j] * T[2 * j + 1] * T[2 * j + 1];
            tl[0] += T[2 * j] * lt[j], tl[1] += T[2 * j + 1] * lt[j];
        }
        /* l* = l̃ - D T (Tᵀ D T)⁻¹ Tᵀ l̃, D = diag(l) */
        double det = M2[0] * M2[2] - M2[1] * M2[1];
        if (!(fabs(det) > 0)) { st = cs_error_set(err, CS_ERR_NUMERIC, "bff: degenerate boundary"); goto done; }
        double y0 = (M2[2] * tl[0] - M2[1] * tl[1]) / det, y1 = (M2[0] * tl[1] - M2[1] * tl[0]) / det;
        double x[2] = {0, 0};
        for (int64_t j = 0; j < nb; ++j) {
            double ls = lt[j] - l[j] * (T[2 * j] * y0 + T[2 * j + 1] * y1);
            out[2 * m.loop[j]] = x[0], out[2 * m.loop[j] + 1] = x[1];
            x[0] += ls * T[2 * j], x[1] += ls * T[2 * j + 1];
        }
        for (int64_t v = 0; v < nv; ++v)
            if (!m.used[v]) out[2 * v] = xy[2 * v], out[2 * v + 1] = xy[2 * v + 1];
        st = cotan_extend(&m, wb, F, 2, out, err);
        if (st != CS_OK) goto done;
        /* rigid placement: the centroid of the used vertices as in the input */
        double ci[2] = {0, 0}, co[2] = {0, 0};
        int64_t nu = 0;
        for (int64_t v = 0; v < nv; ++v)
            if (m.used[v]) ci[0] += xy[2 * v], ci[1] += xy[2 * v + 1], co[0] += out[2 * v], co[1] += out[2 * v + 1], ++nu;
        for (int64_t v = 0; v < nv; ++v)
            if (m.used[v]) out[2 * v] += (ci[0] - co[0]) / (double)nu, out[2 * v + 1] += (ci[1] - co[1]) / (double)nu;
    }
done:
    cs_free(wb), cs_free(k), cs_free(u), cs_free(kt), cs_free(Lu), cs_free(l), cs_free(lt), cs_free(T);
    cs_cholesky_destroy(&F), cs_cholesky_destroy(&FN), cs_sparse_destroy(&A), cs_sparse_destroy(&AN);
    mesh_free(&m);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Edits on layouts */

/* The layout's rest curves, finely sampled (16 edges x 4 per segment) for remapping offsets:
 * *P (caller frees) holds np points per segment, segment after segment, *ns coordinates. */
static cs_status sample_rest_curves(const cs_layout *L, double **P, int64_t *ns, int64_t *np, cs_error *err)
{
    *P = NULL;
    cs_design_def dd = cs_layout_design_def(L, NULL);
    dd.edges_per_segment = 16, dd.oversample = 4;
    cs_design *d = cs_design_create(&dd, err);
    if (!d) return err ? err->status : CS_ERR_INVALID;
    *ns = cs_design_nsamples(d), *np = cs_design_segment_npoints(d);
    double *q = cs_malloc(sizeof(double) * (size_t)cs_design_nvars(d));
    *P = cs_malloc(sizeof(double) * (size_t)*ns);
    cs_status st = (!q || !*P) ? cs_error_set(err, CS_ERR_NOMEM, "layout: out of memory") : CS_OK;
    if (st == CS_OK) cs_layout_q(L, q), st = cs_design_sample(d, q, *P, NULL, err);
    cs_free(q);
    cs_design_destroy(&d);
    return st;
}

cs_status csi_layout_map_points(cs_layout *L, csi_layout_point_map map, void *ctx, cs_error *err)
{
    double *P;
    int64_t ns, np;
    cs_status st = sample_rest_curves(L, &P, &ns, &np, err);
    if (st == CS_OK) st = map(ctx, ns / 2, P, P, err);
    if (st == CS_OK) st = map(ctx, L->nnodes, L->xy, L->xy, err);
    const int64_t k = L->control_points;
    for (int64_t s = 0; s < cs_layout_nsegments(L) && st == CS_OK; ++s)
        csi_layout_fit_offsets(np, P + 2 * np * s, k, L->offsets + k * s);
    cs_free(P);
    return st;
}

typedef struct dir_edge {
    int64_t a, b, t; /* directed edge a→b of CCW triangle t */
} dir_edge;
static int dir_edge_cmp(const void *x, const void *y)
{
    const dir_edge *p = x, *q = y;
    return p->a != q->a ? (p->a < q->a ? -1 : 1) : (p->b != q->b ? (p->b < q->b ? -1 : 1) : 0);
}

/* Offsets after a piecewise-linear mesh map (harmonic, BFF) from the node positions before
 * (L->xy, mesh L->tris) to `after`: each sampled rest point of a segment a→b (a mesh edge) is
 * carried by the affine map of the triangle on its side of the chord (the other one, or the
 * nearest along the curve, at the boundary), then the offsets are read off the image. */
static cs_status mesh_remap_offsets(cs_layout *L, const double *after, cs_error *err)
{
    const int64_t k = L->control_points, nt = L->ntris;
    if (k == 0) return CS_OK;
    double *P;
    int64_t ns, np;
    cs_status st = sample_rest_curves(L, &P, &ns, &np, err);
    dir_edge *he = cs_malloc(sizeof(dir_edge) * 3 * (size_t)nt);
    if (st == CS_OK && !he) st = cs_error_set(err, CS_ERR_NOMEM, "layout: out of memory");
    for (int64_t t = 0; t < nt && st == CS_OK; ++t)
        for (int e = 0; e < 3; ++e) {
            dir_edge h = {L->tris[3 * t + e], L->tris[3 * t + (e + 1) % 3], t};
            he[3 * t + e] = h;
        }
    if (st == CS_OK) qsort(he, 3 * (size_t)nt, sizeof(dir_edge), dir_edge_cmp);
    for (int64_t c = 0; c < L->ncurves && st == CS_OK; ++c)
        for (int64_t i = L->curve_start[c]; i + 1 < L->curve_start[c + 1]; ++i) {
            int64_t a = L->curve_nodes[i], b = L->curve_nodes[i + 1], s = i - c;
            /* triangles left (a→b) and right (b→a) of the chord */
            dir_edge kl = {a, b, 0}, kr = {b, a, 0};
            const dir_edge *fl = bsearch(&kl, he, 3 * (size_t)nt, sizeof(dir_edge), dir_edge_cmp);
            const dir_edge *fr = bsearch(&kr, he, 3 * (size_t)nt, sizeof(dir_edge), dir_edge_cmp);
            int64_t tl = fl ? fl->t : -1, tr = fr ? fr->t : -1;
            if (tl < 0 && tr < 0) continue; /* not a mesh edge: offsets kept */
            double *S = P + 2 * np * s;
            const double *pa = L->xy + 2 * a, *pb = L->xy + 2 * b;
            for (int64_t j = 0; j < np; ++j) {
                double *x = S + 2 * j;
                double side = (pb[0] - pa[0]) * (x[1] - pa[1]) - (pb[1] - pa[1]) * (x[0] - pa[0]);
                int64_t t = (side >= 0 && tl >= 0) || tr < 0 ? tl : tr;
                const int64_t *T = L->tris + 3 * t;
                const double *v0 = L->xy + 2 * T[0], *v1 = L->xy + 2 * T[1], *v2 = L->xy + 2 * T[2];
                double e1[2] = {v1[0] - v0[0], v1[1] - v0[1]}, e2[2] = {v2[0] - v0[0], v2[1] - v0[1]};
                double det = e1[0] * e2[1] - e1[1] * e2[0], r[2] = {x[0] - v0[0], x[1] - v0[1]};
                double l1 = (r[0] * e2[1] - r[1] * e2[0]) / det, l2 = (e1[0] * r[1] - e1[1] * r[0]) / det, l0 = 1 - l1 - l2;
                const double *w0 = after + 2 * T[0], *w1 = after + 2 * T[1], *w2 = after + 2 * T[2];
                x[0] = l0 * w0[0] + l1 * w1[0] + l2 * w2[0], x[1] = l0 * w0[1] + l1 * w1[1] + l2 * w2[1];
            }
            csi_layout_fit_offsets(np, S, k, L->offsets + k * s);
        }
    cs_free(P), cs_free(he);
    return st;
}

static cs_status mobius_cb(void *ctx, int64_t n, const double *in, double *out, cs_error *err)
{
    return cs_mobius_map(ctx, n, in, out, err);
}
typedef struct rbf_ctx {
    int64_t n;
    const cs_rbf_point *p;
} rbf_ctx;
static cs_status rbf_cb(void *ctx, int64_t n, const double *in, double *out, cs_error *err)
{
    (void)err;
    rbf_ctx *c = ctx;
    cs_rbf_map(c->n, c->p, n, in, out);
    return CS_OK;
}

static double tri_area(const double *xy, const int64_t *T)
{
    const double *a = xy + 2 * T[0], *b = xy + 2 * T[1], *c = xy + 2 * T[2];
    return 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
}

/* A point map must keep every cell of the layout oriented (signed area of its triangles of the
 * same sign and not collapsed): one that folds it, e.g. an attracting RBF point strong enough to
 * pull nodes past its centre, would cross the beams and make degenerate rods further on. */
static cs_status check_unfolded(const cs_layout *L, const double *before, int64_t e, const char *what, cs_error *err)
{
    for (int64_t t = 0; t < L->ntris; ++t) {
        const int64_t *T = L->tris + 3 * t;
        double a0 = tri_area(before, T), a1 = tri_area(L->xy, T);
        if (a0 != 0 && !(a1 / a0 > 1e-6))
            return cs_error_set(err, CS_ERR_INVALID,
                                "edits: edit %lld (%s) folds the layout: cell %lld (nodes %lld, %lld, %lld) is %s; a "
                                "weaker or wider edit keeps the map one-to-one",
                                (long long)e, what, (long long)t, (long long)T[0], (long long)T[1], (long long)T[2],
                                a1 / a0 < 0 ? "turned over" : "collapsed");
    }
    return CS_OK;
}

cs_status cs_layout_apply_edits(cs_layout *L, int64_t nedits, const cs_layout_edit *edits, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!L || (nedits > 0 && !edits)) return cs_error_set(err, CS_ERR_INVALID, "edits: NULL argument");
    for (int64_t e = 0; e < nedits; ++e) {
        const cs_layout_edit *E = edits + e;
        cs_status st = CS_OK;
        double *before = NULL; /* node positions before a point map, for check_unfolded */
        bool map = E->kind == CS_EDIT_MOBIUS || E->kind == CS_EDIT_RBF || E->kind == CS_EDIT_HARMONIC || E->kind == CS_EDIT_BFF;
        if (map && L->ntris > 0) {
            before = cs_malloc(sizeof(double) * 2 * (size_t)L->nnodes);
            if (!before) return cs_error_set(err, CS_ERR_NOMEM, "edits: out of memory");
            memcpy(before, L->xy, sizeof(double) * 2 * (size_t)L->nnodes);
        }
        switch (E->kind) {
        case CS_EDIT_MOBIUS: st = csi_layout_map_points(L, mobius_cb, (void *)&E->mobius, err); break;
        case CS_EDIT_RBF: {
            for (int64_t p = 0; p < E->nrbf && st == CS_OK; ++p) {
                double v[4] = {E->rbf[p].centre[0], E->rbf[p].centre[1], E->rbf[p].strength, E->rbf[p].extent};
                if (!cs_all_finite(v, 4) || !(E->rbf[p].extent > 0))
                    st = cs_error_set(err, CS_ERR_INVALID, "edits: RBF point %lld must be finite with extent > 0", (long long)p);
            }
            rbf_ctx c = {E->nrbf, E->rbf};
            if (st == CS_OK) st = csi_layout_map_points(L, rbf_cb, &c, err);
            break;
        }
        case CS_EDIT_HARMONIC:
        case CS_EDIT_BFF: {
            if (L->ntris == 0) return cs_error_set(err, CS_ERR_INVALID, "edits: edit %lld needs a triangulated layout", (long long)e);
            double *o = cs_malloc(sizeof(double) * 2 * (size_t)L->nnodes);
            if (!o) {
                cs_free(before);
                return cs_error_set(err, CS_ERR_NOMEM, "edits: out of memory");
            }
            st = E->kind == CS_EDIT_HARMONIC
                     ? cs_harmonic_map(L->nnodes, L->xy, L->ntris, L->tris, E->npoly, E->poly, E->weights, o, err)
                     : cs_bff_map(L->nnodes, L->xy, L->ntris, L->tris, E->bff_target, E->bff_value, o, err);
            if (st == CS_OK) st = mesh_remap_offsets(L, o, err);
            if (st == CS_OK) memcpy(L->xy, o, sizeof(double) * 2 * (size_t)L->nnodes);
            cs_free(o);
            break;
        }
        case CS_EDIT_DROP_LONG: st = cs_layout_drop_long(L, E->max_length, err); break;
        case CS_EDIT_REMOVE_NODES: st = cs_layout_remove_nodes(L, E->nremove, E->remove, err); break;
        default: st = cs_error_set(err, CS_ERR_INVALID, "edits: unknown kind %d", (int)E->kind);
        }
        static const char *names[] = {[CS_EDIT_MOBIUS] = "mobius", [CS_EDIT_RBF] = "rbf", [CS_EDIT_HARMONIC] = "harmonic",
                                      [CS_EDIT_BFF] = "bff"};
        if (st == CS_OK && before) st = check_unfolded(L, before, e, names[E->kind], err);
        cs_free(before);
        if (st != CS_OK) return st;
    }
    return CS_OK;
}
