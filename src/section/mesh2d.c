/* Conforming Delaunay meshes of simple polygons (see mesh2d.h). */
#include "section/mesh2d.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Relative tolerance of the orientation and in-circle predicates: results smaller
 * than this times the magnitude of their terms count as zero (degenerate), which
 * keeps collinear boundary points and cocircular lattice points from producing
 * inverted triangles. */
#define PRED_EPS 1e-12
/* Lattice points closer than this times h to the boundary are dropped: segments are
 * at most h long, so such points stay outside every segment's diametral circle. */
#define LATTICE_CLEARANCE 0.55
/* Super-triangle size in units of the polygon's bounding box. */
#define SUPER_SCALE 50.0
/* Rounds of missing-segment splitting before giving up. */
#define MAX_SPLIT_ROUNDS 40

/* ---- polygon helpers ------------------------------------------------------------ */

double csi_mesh2d_orient2d(const double a[2], const double b[2], const double c[2])
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

double csi_mesh2d_polygon_area(int n, const double *xy)
{
    /* Shoelace formula (Green's theorem), relative to vertex 0 to limit cancellation. */
    double s = 0.0;
    for (int i = 1; i + 1 < n; ++i) s += csi_mesh2d_orient2d(xy, xy + 2 * i, xy + 2 * (i + 1));
    return 0.5 * s;
}

bool csi_mesh2d_polygon_contains(int n, const double *xy, const double p[2])
{
    bool in = false;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        const double *a = xy + 2 * i, *b = xy + 2 * j;
        if ((a[1] > p[1]) != (b[1] > p[1])) {
            double x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if (p[0] < x) in = !in;
        }
    }
    return in;
}

double csi_mesh2d_segment_distance(const double a[2], const double b[2], const double p[2])
{
    double dx = b[0] - a[0], dy = b[1] - a[1];
    double ll = dx * dx + dy * dy;
    double t = ll > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / ll : 0.0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    return hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

void csi_mesh2d_polygon_box(int n, const double *xy, double lo[2], double hi[2])
{
    lo[0] = lo[1] = INFINITY;
    hi[0] = hi[1] = -INFINITY;
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 2; ++c) {
            lo[c] = fmin(lo[c], xy[2 * i + c]);
            hi[c] = fmax(hi[c], xy[2 * i + c]);
        }
}

/* Sign of the orientation of (a, b, c) with the relative tolerance PRED_EPS. */
static int orient_sign(const double *a, const double *b, const double *c)
{
    double l = (b[0] - a[0]) * (c[1] - a[1]), r = (b[1] - a[1]) * (c[0] - a[0]);
    double det = l - r, tol = PRED_EPS * (fabs(l) + fabs(r));
    return det > tol ? 1 : det < -tol ? -1 : 0;
}

/* q (collinear with [a, b]) lies within the closed segment's bounding box. */
static bool within_box(const double *a, const double *b, const double *q)
{
    return fmin(a[0], b[0]) <= q[0] && q[0] <= fmax(a[0], b[0]) && fmin(a[1], b[1]) <= q[1] &&
           q[1] <= fmax(a[1], b[1]);
}

bool csi_mesh2d_segments_touch(const double a[2], const double b[2], const double c[2], const double d[2])
{
    int o1 = orient_sign(a, b, c), o2 = orient_sign(a, b, d);
    int o3 = orient_sign(c, d, a), o4 = orient_sign(c, d, b);
    if (o1 * o2 < 0 && o3 * o4 < 0) return true;
    return (o1 == 0 && within_box(a, b, c)) || (o2 == 0 && within_box(a, b, d)) ||
           (o3 == 0 && within_box(c, d, a)) || (o4 == 0 && within_box(c, d, b));
}

/* ---- incremental Delaunay triangulation (Lawson flips) --------------------------- */

/* Triangles store their corners counter-clockwise and, in n[3t + i], the neighbour
 * across the edge opposite corner i (-1 on the super-triangle's hull). Vertices 0..2
 * are the super-triangle. */
typedef struct dt {
    double *xy;
    int nv, cap_v;
    int *v, *n;
    int nt, cap_t;
    int last; /* start of the next point-location walk */
} dt;

static bool grow(void **p, int *cap, int need, size_t elem)
{
    if (need <= *cap) return true;
    int c = *cap ? *cap : 64;
    while (c < need) c *= 2;
    void *q = cs_realloc(*p, (size_t)c * elem);
    if (!q) return false;
    *p = q;
    *cap = c;
    return true;
}

static void dt_free(dt *d)
{
    cs_free(d->xy);
    cs_free(d->v);
    cs_free(d->n);
    memset(d, 0, sizeof *d);
}

static int dt_add_vertex(dt *d, const double p[2])
{
    if (!grow((void **)&d->xy, &d->cap_v, 2 * (d->nv + 1), sizeof *d->xy)) return -1;
    d->xy[2 * d->nv] = p[0];
    d->xy[2 * d->nv + 1] = p[1];
    return d->nv++;
}

/* Reserve room for k more triangles (v and n grow together). */
static bool dt_reserve(dt *d, int k)
{
    int cap_n = d->cap_t;
    return grow((void **)&d->v, &d->cap_t, 3 * (d->nt + k), sizeof *d->v) &&
           grow((void **)&d->n, &cap_n, 3 * (d->nt + k), sizeof *d->n);
}

static void tri_set(dt *d, int t, int a, int b, int c, int na, int nb, int nc)
{
    int *v = d->v + 3 * t, *n = d->n + 3 * t;
    v[0] = a, v[1] = b, v[2] = c;
    n[0] = na, n[1] = nb, n[2] = nc;
}

/* In triangle t, make the neighbour pointer that was `from` point to `to`. */
static void nb_replace(dt *d, int t, int from, int to)
{
    if (t < 0) return;
    for (int i = 0; i < 3; ++i)
        if (d->n[3 * t + i] == from) {
            d->n[3 * t + i] = to;
            return;
        }
}

static const double *P(const dt *d, int i) { return d->xy + 2 * i; }

/* Start a triangulation with a super-triangle enclosing the box [lo, hi]. */
static bool dt_init(dt *d, const double lo[2], const double hi[2])
{
    memset(d, 0, sizeof *d);
    double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
    double m = SUPER_SCALE * fmax(hi[0] - lo[0], hi[1] - lo[1]);
    const double s[3][2] = {{cx - 3 * m, cy - m}, {cx + 3 * m, cy - m}, {cx, cy + 2 * m}};
    for (int i = 0; i < 3; ++i)
        if (dt_add_vertex(d, s[i]) < 0) return false;
    if (!dt_reserve(d, 1)) return false;
    tri_set(d, 0, 0, 1, 2, -1, -1, -1);
    d->nt = 1;
    return true;
}

/* Where a point lies relative to the triangulation. */
typedef struct where {
    int tri;    /* containing triangle, -1 if the walk failed */
    int edge;   /* corner opposite the edge p lies on, -1 if strictly inside */
    int vertex; /* existing vertex at p, -1 if none */
} where;

/* Classify p against triangle t; returns the corner to walk across, or -1 when p is in t. */
static int classify(const dt *d, int t, const double *p, int rot, where *w)
{
    int zeros = 0, zi = -1, zj = -1;
    for (int k = 0; k < 3; ++k) {
        int i = (k + rot) % 3;
        int s = orient_sign(P(d, d->v[3 * t + (i + 1) % 3]), P(d, d->v[3 * t + (i + 2) % 3]), p);
        if (s < 0) return i;
        if (s == 0) {
            zj = zi;
            zi = i;
            ++zeros;
        }
    }
    w->tri = t;
    w->edge = zeros == 1 ? zi : -1;
    w->vertex = zeros >= 2 ? d->v[3 * t + (3 - zi - zj)] : -1;
    return -1;
}

/* Visibility walk from the last triangle; rotating the first edge tested each step
 * prevents cycling, and a full scan is the fallback. */
static where locate(const dt *d, const double *p)
{
    where w = {-1, -1, -1};
    int t = d->last >= 0 && d->last < d->nt ? d->last : 0;
    for (int step = 0; step < 4 * d->nt + 16 && t >= 0; ++step) {
        int across = classify(d, t, p, step, &w);
        if (across < 0) return w;
        t = d->n[3 * t + across];
    }
    for (t = 0; t < d->nt; ++t)
        if (classify(d, t, p, 0, &w) < 0) return w;
    w.tri = -1;
    return w;
}

/* True when d lies strictly inside the circumcircle of the counter-clockwise (a, b, c). */
static bool in_circle(const double *a, const double *b, const double *c, const double *d)
{
    double adx = a[0] - d[0], ady = a[1] - d[1];
    double bdx = b[0] - d[0], bdy = b[1] - d[1];
    double cdx = c[0] - d[0], cdy = c[1] - d[1];
    double al = adx * adx + ady * ady, bl = bdx * bdx + bdy * bdy, cl = cdx * cdx + cdy * cdy;
    double det = al * (bdx * cdy - bdy * cdx) + bl * (cdx * ady - cdy * adx) +
                 cl * (adx * bdy - ady * bdx);
    double mag = al * (fabs(bdx * cdy) + fabs(bdy * cdx)) + bl * (fabs(cdx * ady) + fabs(cdy * adx)) +
                 cl * (fabs(adx * bdy) + fabs(ady * bdx));
    return det > PRED_EPS * mag;
}

/* Restore the Delaunay property around a new point: every triangle on the stack has
 * the new point at corner 0, and its opposite edge is flipped when the apex across it
 * is inside its circumcircle (Lawson 1977), provided the quadrilateral is convex. */
static void legalize(dt *d, int *stack, int cap, int top)
{
    while (top > 0 && top + 2 <= cap) {
        int t = stack[--top];
        int o = d->n[3 * t];
        if (o < 0) continue;
        int j = 0;
        while (d->n[3 * o + j] != t) ++j;
        int p = d->v[3 * t], b = d->v[3 * t + 1], c = d->v[3 * t + 2];
        int q = d->v[3 * o + j];
        if (!in_circle(P(d, p), P(d, b), P(d, c), P(d, q))) continue;
        if (orient_sign(P(d, p), P(d, b), P(d, q)) <= 0 || orient_sign(P(d, p), P(d, q), P(d, c)) <= 0)
            continue;
        int n_bq = d->n[3 * o + (j + 1) % 3], n_qc = d->n[3 * o + (j + 2) % 3];
        int n_ca = d->n[3 * t + 1], n_ab = d->n[3 * t + 2];
        tri_set(d, t, p, b, q, n_bq, o, n_ab);
        tri_set(d, o, p, q, c, n_qc, n_ca, t);
        nb_replace(d, n_bq, o, t);
        nb_replace(d, n_ca, t, o);
        stack[top++] = t;
        stack[top++] = o;
    }
}

/* Split triangle t into three around vertex p. */
static void split3(dt *d, int t, int p, int *stack, int *top)
{
    int x[3] = {d->v[3 * t], d->v[3 * t + 1], d->v[3 * t + 2]};
    int nb[3] = {d->n[3 * t], d->n[3 * t + 1], d->n[3 * t + 2]};
    int tk[3] = {t, d->nt, d->nt + 1};
    d->nt += 2;
    for (int k = 0; k < 3; ++k) {
        tri_set(d, tk[k], p, x[(k + 1) % 3], x[(k + 2) % 3], nb[k], tk[(k + 1) % 3],
                tk[(k + 2) % 3]);
        nb_replace(d, nb[k], t, tk[k]);
        stack[(*top)++] = tk[k];
    }
}

/* Split triangle t and its neighbour across the edge opposite corner e around p. */
static bool split4(dt *d, int t, int e, int p, int *stack, int *top)
{
    int a = d->v[3 * t + e], b = d->v[3 * t + (e + 1) % 3], c = d->v[3 * t + (e + 2) % 3];
    int o = d->n[3 * t + e];
    if (o < 0) return false;
    int n_ca = d->n[3 * t + (e + 1) % 3], n_ab = d->n[3 * t + (e + 2) % 3];
    int j = 0;
    while (d->n[3 * o + j] != t) ++j;
    int q = d->v[3 * o + j];
    int n_bq = d->n[3 * o + (j + 1) % 3], n_qc = d->n[3 * o + (j + 2) % 3];
    int t2 = d->nt, t4 = d->nt + 1;
    d->nt += 2;
    tri_set(d, t, p, a, b, n_ab, t4, t2);
    tri_set(d, t2, p, c, a, n_ca, t, o);
    tri_set(d, o, p, q, c, n_qc, t2, t4);
    tri_set(d, t4, p, b, q, n_bq, o, t);
    nb_replace(d, n_ca, t, t2);
    nb_replace(d, n_bq, o, t4);
    int list[4] = {t, t2, o, t4};
    for (int k = 0; k < 4; ++k) stack[(*top)++] = list[k];
    return true;
}

/* Insert point p; returns its vertex index (an existing one if p coincides with it),
 * -1 when out of memory, -2 when p cannot be located. */
static int dt_insert(dt *d, const double p[2], int **stack, int *cap_stack)
{
    where w = locate(d, p);
    if (w.tri < 0) return -2;
    if (w.vertex >= 0) return w.vertex;
    if (!dt_reserve(d, 2)) return -1;
    if (!grow((void **)stack, cap_stack, 3 * d->nt + 16, sizeof **stack)) return -1;
    int id = dt_add_vertex(d, p);
    if (id < 0) return -1;
    int top = 0;
    if (w.edge < 0)
        split3(d, w.tri, id, *stack, &top);
    else if (!split4(d, w.tri, w.edge, id, *stack, &top))
        return -2;
    legalize(d, *stack, *cap_stack, top);
    d->last = w.tri;
    return id;
}

/* ---- mesh construction ------------------------------------------------------------ */

/* Work state of one mesh build. */
typedef struct builder {
    dt d;
    int *stack;
    int cap_stack;
    int *loop; /* boundary vertices in order */
    int nloop, cap_loop;
    cs_error *err;
} builder;

static cs_status insert_point(builder *b, const double p[2], int *id)
{
    *id = dt_insert(&b->d, p, &b->stack, &b->cap_stack);
    if (*id == -1) return cs_error_set(b->err, CS_ERR_NOMEM, "section mesh: out of memory");
    if (*id < 0)
        return cs_error_set(b->err, CS_ERR_NUMERIC, "section mesh: point (%g, %g) not located",
                            p[0], p[1]);
    return CS_OK;
}

static cs_status loop_push(builder *b, int id)
{
    if (!grow((void **)&b->loop, &b->cap_loop, b->nloop + 1, sizeof *b->loop))
        return cs_error_set(b->err, CS_ERR_NOMEM, "section mesh: out of memory");
    b->loop[b->nloop++] = id;
    return CS_OK;
}

/* Insert the polygon vertices and the points dividing each edge into pieces <= h. */
static cs_status insert_boundary(builder *b, int n, const double *poly, double h)
{
    for (int i = 0; i < n; ++i) {
        const double *a = poly + 2 * i, *c = poly + 2 * ((i + 1) % n);
        int pieces = (int)ceil(hypot(c[0] - a[0], c[1] - a[1]) / h - 1e-9);
        if (pieces < 1) pieces = 1;
        for (int k = 0; k < pieces; ++k) {
            double t = (double)k / pieces, p[2] = {a[0] + t * (c[0] - a[0]), a[1] + t * (c[1] - a[1])};
            int id;
            cs_status st = insert_point(b, p, &id);
            if (st == CS_OK && id != b->d.nv - 1)
                st = cs_error_set(b->err, CS_ERR_NUMERIC, "section mesh: boundary point %d repeated", i);
            if (st == CS_OK) st = loop_push(b, id);
            if (st != CS_OK) return st;
        }
    }
    return CS_OK;
}

/* Lattice point p is kept when strictly inside and far enough from every edge. */
static bool lattice_keeps(int n, const double *poly, double clearance, const double p[2])
{
    if (!csi_mesh2d_polygon_contains(n, poly, p)) return false;
    for (int i = 0; i < n; ++i)
        if (csi_mesh2d_segment_distance(poly + 2 * i, poly + 2 * ((i + 1) % n), p) < clearance) return false;
    return true;
}

/* Fill the interior with an equilateral lattice of spacing h centred on the box (rows
 * shifted by -h/4 and +h/4 alternately), visited row by row in alternating directions
 * so each point-location walk starts next to its target. */
static cs_status insert_lattice(builder *b, int n, const double *poly, double h, const double lo[2],
                                const double hi[2])
{
    double dy = h * sqrt(3.0) / 2.0;
    int rows = (int)floor((hi[1] - lo[1]) / dy) + 1, cols = (int)floor((hi[0] - lo[0]) / h) + 2;
    double y0 = 0.5 * (lo[1] + hi[1]) - 0.5 * (rows - 1) * dy;
    double x0 = 0.5 * (lo[0] + hi[0]) - 0.5 * (cols - 1) * h;
    for (int r = 0; r < rows; ++r)
        for (int k = 0; k < cols; ++k) {
            int c = r % 2 ? cols - 1 - k : k;
            double p[2] = {x0 + h * (c + (r % 2 ? 0.5 : 0.0)) - 0.25 * h, y0 + r * dy};
            if (!lattice_keeps(n, poly, LATTICE_CLEARANCE * h, p)) continue;
            int id;
            cs_status st = insert_point(b, p, &id);
            if (st != CS_OK) return st;
        }
    return CS_OK;
}

int csi_mesh2d_cmp_key(const void *pa, const void *pb)
{
    int64_t a = *(const int64_t *)pa, b = *(const int64_t *)pb;
    return (a > b) - (a < b);
}

int64_t csi_mesh2d_edge_key(int nv, int a, int b)
{
    return a < b ? (int64_t)a * nv + b : (int64_t)b * nv + a;
}

int64_t *csi_mesh2d_edge_keys(int nv, int nt, const int *tri)
{
    int64_t *k = cs_malloc((size_t)(3 * nt + 1) * sizeof *k);
    if (!k) return NULL;
    for (int t = 0; t < nt; ++t)
        for (int i = 0; i < 3; ++i) k[3 * t + i] = csi_mesh2d_edge_key(nv, tri[3 * t + i], tri[3 * t + (i + 1) % 3]);
    qsort(k, (size_t)(3 * nt), sizeof *k, csi_mesh2d_cmp_key);
    return k;
}

/* How many times edge (a, b) occurs among the sorted keys. */
static int edge_count(const int64_t *keys, int m, int nv, int a, int b)
{
    int64_t key = csi_mesh2d_edge_key(nv, a, b);
    const int64_t *hit = bsearch(&key, keys, (size_t)m, sizeof key, csi_mesh2d_cmp_key);
    if (!hit) return 0;
    const int64_t *lo = hit, *hi = hit;
    while (lo > keys && lo[-1] == key) --lo;
    while (hi + 1 < keys + m && hi[1] == key) ++hi;
    return (int)(hi - lo) + 1;
}

/* Split every boundary segment that is not a triangulation edge at its midpoint;
 * *done tells whether all were already present. */
static cs_status split_missing(builder *b, bool *done)
{
    int64_t *keys = csi_mesh2d_edge_keys(b->d.nv, b->d.nt, b->d.v);
    if (!keys) return cs_error_set(b->err, CS_ERR_NOMEM, "section mesh: out of memory");
    /* the keys describe the triangulation as it was: inserting midpoints below adds
     * triangles (and vertices) that the key array does not have */
    int nv = b->d.nv, n = b->nloop, nkeys = 3 * b->d.nt;
    int *old = b->loop;
    b->loop = NULL;
    b->nloop = b->cap_loop = 0;
    cs_status st = CS_OK;
    *done = true;
    for (int k = 0; k < n && st == CS_OK; ++k) {
        int a = old[k], c = old[(k + 1) % n];
        st = loop_push(b, a);
        if (st != CS_OK || edge_count(keys, nkeys, nv, a, c) > 0) continue;
        *done = false;
        double m[2] = {0.5 * (P(&b->d, a)[0] + P(&b->d, c)[0]), 0.5 * (P(&b->d, a)[1] + P(&b->d, c)[1])};
        int id;
        st = insert_point(b, m, &id);
        if (st == CS_OK && id != b->d.nv - 1)
            st = cs_error_set(b->err, CS_ERR_NUMERIC, "section mesh: segment midpoint is a vertex");
        if (st == CS_OK) st = loop_push(b, id);
    }
    cs_free(old);
    cs_free(keys);
    return st;
}

/* Split missing segments until every boundary segment is a triangulation edge. */
static cs_status recover_segments(builder *b)
{
    for (int round = 0; round < MAX_SPLIT_ROUNDS; ++round) {
        bool done = false;
        cs_status st = split_missing(b, &done);
        if (st != CS_OK || done) return st;
    }
    return cs_error_set(b->err, CS_ERR_NUMERIC,
                        "section mesh: boundary segments still missing after %d splitting rounds",
                        MAX_SPLIT_ROUNDS);
}

/* Mark the triangles outside the polygon: flood from the super-triangle's corners
 * without crossing a boundary segment. */
static cs_status mark_outside(builder *b, bool *outside)
{
    dt *d = &b->d;
    int *next = cs_malloc((size_t)d->nv * sizeof *next), *queue = cs_malloc((size_t)d->nt * sizeof *queue);
    if (!next || !queue) {
        cs_free(next);
        cs_free(queue);
        return cs_error_set(b->err, CS_ERR_NOMEM, "section mesh: out of memory");
    }
    for (int i = 0; i < d->nv; ++i) next[i] = -1;
    for (int k = 0; k < b->nloop; ++k) next[b->loop[k]] = b->loop[(k + 1) % b->nloop];
    int head = 0, tail = 0;
    for (int t = 0; t < d->nt; ++t) {
        outside[t] = d->v[3 * t] < 3 || d->v[3 * t + 1] < 3 || d->v[3 * t + 2] < 3;
        if (outside[t]) queue[tail++] = t;
    }
    while (head < tail) {
        int t = queue[head++];
        for (int i = 0; i < 3; ++i) {
            int o = d->n[3 * t + i], x = d->v[3 * t + (i + 1) % 3], y = d->v[3 * t + (i + 2) % 3];
            if (o < 0 || outside[o] || next[x] == y || next[y] == x) continue;
            outside[o] = true;
            queue[tail++] = o;
        }
    }
    cs_free(next);
    cs_free(queue);
    return CS_OK;
}

/* Copy the inside triangles into m, renumbering vertices without the super-triangle. */
static cs_status extract(builder *b, const bool *outside, csi_mesh2d *m)
{
    dt *d = &b->d;
    int *map = cs_malloc((size_t)d->nv * sizeof *map);
    m->tri = cs_malloc((size_t)(3 * d->nt) * sizeof *m->tri);
    m->xy = cs_malloc((size_t)(2 * d->nv) * sizeof *m->xy);
    m->bnd = cs_malloc((size_t)b->nloop * sizeof *m->bnd);
    if (!map || !m->tri || !m->xy || !m->bnd) {
        cs_free(map);
        return cs_error_set(b->err, CS_ERR_NOMEM, "section mesh: out of memory");
    }
    for (int i = 0; i < d->nv; ++i) map[i] = -1;
    for (int t = 0; t < d->nt; ++t) {
        if (outside[t]) continue;
        for (int i = 0; i < 3; ++i) {
            int v = d->v[3 * t + i];
            if (map[v] < 0) {
                map[v] = m->nv++;
                memcpy(m->xy + 2 * map[v], P(d, v), 2 * sizeof(double));
            }
            m->tri[3 * m->nt + i] = map[v];
        }
        ++m->nt;
    }
    cs_status st = CS_OK;
    for (int k = 0; k < b->nloop && st == CS_OK; ++k) {
        m->bnd[m->nb++] = map[b->loop[k]];
        if (map[b->loop[k]] < 0)
            st = cs_error_set(b->err, CS_ERR_NUMERIC, "section mesh: boundary vertex outside the mesh");
    }
    cs_free(map);
    return st;
}

double csi_mesh2d_point_estimate(int n, const double *poly, double h)
{
    double perimeter = 0.0;
    for (int i = 0; i < n; ++i)
        perimeter += hypot(poly[2 * ((i + 1) % n)] - poly[2 * i], poly[2 * ((i + 1) % n) + 1] - poly[2 * i + 1]);
    return fabs(csi_mesh2d_polygon_area(n, poly)) / (h * h * 0.8660254037844386) + perimeter / h;
}

int csi_mesh2d_scale_exponent(int n, const double *xy)
{
    double big = 0.0;
    for (int i = 0; i < 2 * n; ++i) big = fmax(big, fabs(xy[i]));
    return big > 0 && isfinite(big) ? ilogb(big) : 0;
}

void csi_mesh2d_scale(int n, double *xy, int e)
{
    if (e == 0) return;
    for (int i = 0; i < 2 * n; ++i) xy[i] = ldexp(xy[i], e);
}

/* Mesh a polygon of unit size (see csi_mesh2d_build). */
static cs_status build_unit(int n, const double *poly, double h, csi_mesh2d *m, cs_error *err)
{
    if (csi_mesh2d_polygon_area(n, poly) <= 0)
        return cs_error_set(err, CS_ERR_INVALID, "section mesh: need a counter-clockwise polygon and h > 0");
    double points = csi_mesh2d_point_estimate(n, poly, h);
    if (!(points <= CSI_MESH2D_POINTS_MAX))
        return cs_error_set(err, CS_ERR_INVALID, "section mesh: about %.3g points (max %g)", points,
                            CSI_MESH2D_POINTS_MAX);
    double lo[2], hi[2];
    csi_mesh2d_polygon_box(n, poly, lo, hi);
    builder b = {.err = err};
    cs_status st = dt_init(&b.d, lo, hi) ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "section mesh: out of memory");
    if (st == CS_OK) st = insert_boundary(&b, n, poly, h);
    if (st == CS_OK) st = insert_lattice(&b, n, poly, h, lo, hi);
    if (st == CS_OK) st = recover_segments(&b);
    bool *outside = st == CS_OK ? cs_malloc((size_t)b.d.nt * sizeof *outside) : NULL;
    if (st == CS_OK && !outside) st = cs_error_set(err, CS_ERR_NOMEM, "section mesh: out of memory");
    if (st == CS_OK) st = mark_outside(&b, outside);
    if (st == CS_OK) st = extract(&b, outside, m);
    if (st == CS_OK) st = csi_mesh2d_check(m, n, poly, err);
    cs_free(outside);
    cs_free(b.stack);
    cs_free(b.loop);
    dt_free(&b.d);
    if (st != CS_OK) csi_mesh2d_free(m);
    return st;
}

cs_status csi_mesh2d_build(int n, const double *poly, double h, csi_mesh2d *m, cs_error *err)
{
    memset(m, 0, sizeof *m);
    if (n < 3 || !poly || !(h > 0) || !isfinite(h) || !cs_all_finite(poly, 2 * (size_t)n))
        return cs_error_set(err, CS_ERR_INVALID, "section mesh: need a counter-clockwise polygon and h > 0");
    /* the predicates square and multiply coordinates: at unit size nothing overflows or
     * underflows, and scaling by a power of 2 changes no rounding */
    int e = csi_mesh2d_scale_exponent(n, poly);
    double *unit = cs_malloc((size_t)(2 * n) * sizeof *unit);
    if (!unit) return cs_error_set(err, CS_ERR_NOMEM, "section mesh: out of memory");
    memcpy(unit, poly, (size_t)(2 * n) * sizeof *unit);
    csi_mesh2d_scale(n, unit, -e);
    cs_status st = build_unit(n, unit, ldexp(h, -e), m, err);
    if (st == CS_OK) csi_mesh2d_scale(m->nv, m->xy, e);
    cs_free(unit);
    return st;
}

/* ---- verification ------------------------------------------------------------------ */

/* Every triangle counter-clockwise and the areas summing to the polygon's. */
static cs_status check_areas(const csi_mesh2d *m, double poly_area, cs_error *err)
{
    double sum = 0.0;
    for (int t = 0; t < m->nt; ++t) {
        const int *v = m->tri + 3 * t;
        double a2 = csi_mesh2d_orient2d(m->xy + 2 * v[0], m->xy + 2 * v[1], m->xy + 2 * v[2]);
        if (!(a2 > 0))
            return cs_error_set(err, CS_ERR_NUMERIC, "section mesh: triangle %d is not counter-clockwise", t);
        sum += 0.5 * a2;
    }
    if (!(fabs(sum - poly_area) <= 1e-10 * poly_area))
        return cs_error_set(err, CS_ERR_NUMERIC, "section mesh: triangle areas sum to %.17g, polygon area %.17g",
                            sum, poly_area);
    return CS_OK;
}

/* Distance from p to the polygon boundary. */
static double boundary_distance(int n, const double *poly, const double p[2])
{
    double dmin = INFINITY;
    for (int i = 0; i < n; ++i) dmin = fmin(dmin, csi_mesh2d_segment_distance(poly + 2 * i, poly + 2 * ((i + 1) % n), p));
    return dmin;
}

/* The boundary loop: its edges are exactly the mesh edges with one triangle, they lie on
 * the polygon boundary and their lengths add up to the perimeter. */
static cs_status check_boundary(const csi_mesh2d *m, int n, const double *poly, const int64_t *keys,
                                cs_error *err)
{
    int m3 = 3 * m->nt, single = 0;
    for (int i = 0; i < m3;) {
        int j = i;
        while (j < m3 && keys[j] == keys[i]) ++j;
        if (j - i > 2) return cs_error_set(err, CS_ERR_NUMERIC, "section mesh: edge shared by %d triangles", j - i);
        single += j - i == 1;
        i = j;
    }
    if (single != m->nb)
        return cs_error_set(err, CS_ERR_NUMERIC, "section mesh: %d free edges for %d boundary segments", single, m->nb);
    double len = 0.0, perim = 0.0, size = 0.0;
    for (int i = 0; i < n; ++i) {
        const double *a = poly + 2 * i, *c = poly + 2 * ((i + 1) % n);
        perim += hypot(c[0] - a[0], c[1] - a[1]);
        size = fmax(size, fmax(fabs(a[0]), fabs(a[1])));
    }
    for (int k = 0; k < m->nb; ++k) {
        int a = m->bnd[k], c = m->bnd[(k + 1) % m->nb];
        const double *pa = m->xy + 2 * a, *pc = m->xy + 2 * c;
        double mid[2] = {0.5 * (pa[0] + pc[0]), 0.5 * (pa[1] + pc[1])};
        if (edge_count(keys, m3, m->nv, a, c) != 1 || boundary_distance(n, poly, mid) > 1e-9 * size)
            return cs_error_set(err, CS_ERR_NUMERIC, "section mesh: boundary segment %d is not a mesh edge", k);
        len += hypot(pc[0] - pa[0], pc[1] - pa[1]);
    }
    if (!(fabs(len - perim) <= 1e-10 * perim))
        return cs_error_set(err, CS_ERR_NUMERIC, "section mesh: boundary length %.17g, perimeter %.17g", len, perim);
    return CS_OK;
}

cs_status csi_mesh2d_check(const csi_mesh2d *m, int n, const double *poly, cs_error *err)
{
    cs_status st = check_areas(m, fabs(csi_mesh2d_polygon_area(n, poly)), err);
    if (st != CS_OK) return st;
    int64_t *keys = csi_mesh2d_edge_keys(m->nv, m->nt, m->tri);
    if (!keys) return cs_error_set(err, CS_ERR_NOMEM, "section mesh: out of memory");
    st = check_boundary(m, n, poly, keys, err);
    cs_free(keys);
    return st;
}

void csi_mesh2d_free(csi_mesh2d *m)
{
    cs_free(m->xy);
    cs_free(m->tri);
    cs_free(m->bnd);
    memset(m, 0, sizeof *m);
}
