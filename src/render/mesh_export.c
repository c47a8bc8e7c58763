/* Swept-solid export of rod centrelines: outline rings in averaged material frames, quads
 * between rings, polygon caps; OBJ or PLY ASCII through the atomic writer (design note in
 * cshell/mesh_export.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cshell/io.h"
#include "cshell/mesh_export.h"
#include "cshell/render.h"
#include "geom/vec3.h"
#include "render/mesh_internal.h"

void cs_export_rods_counts(const cs_export_rods *scene, int64_t *nvertices, int64_t *nfaces)
{
    int64_t nv = 0, nf = 0;
    if (scene && scene->polylines)
        for (int64_t i = 0; i < scene->npolylines; ++i) {
            int64_t n = scene->polylines[i].count;
            nv += n * scene->outline_count;
            nf += (n - 1) * scene->outline_count + 2;
        }
    if (nvertices) *nvertices = nv;
    if (nfaces) *nfaces = nf;
}

static cs_status check_scene(const cs_export_rods *sc, bool *with_values, cs_error *err)
{
    if (!sc) return cs_error_set(err, CS_ERR_INVALID, "mesh export: scene is NULL");
    if (sc->npolylines < 1 || !sc->polylines)
        return cs_error_set(err, CS_ERR_INVALID, "mesh export: the scene has no polylines");
    if (sc->outline_count < 3 || !sc->outline)
        return cs_error_set(err, CS_ERR_INVALID, "mesh export: the outline needs at least 3 vertices");
    if (!cs_all_finite(sc->outline, 2 * (size_t)sc->outline_count))
        return cs_error_set(err, CS_ERR_INVALID, "mesh export: the outline contains NaN or Inf");
    int64_t nvals = 0;
    for (int64_t i = 0; i < sc->npolylines; ++i) {
        const cs_export_polyline *p = &sc->polylines[i];
        if (p->count < 2 || !p->points || !p->d1 || !p->d2)
            return cs_error_set(err, CS_ERR_INVALID,
                                "mesh export: polyline %lld needs at least 2 points and a frame per edge", (long long)i);
        size_t n = (size_t)p->count;
        if (!cs_all_finite(p->points, 3 * n) || !cs_all_finite(p->d1, 3 * (n - 1)) ||
            !cs_all_finite(p->d2, 3 * (n - 1)) || (p->values && !cs_all_finite(p->values, n)))
            return cs_error_set(err, CS_ERR_INVALID, "mesh export: polyline %lld contains NaN or Inf", (long long)i);
        nvals += p->values != NULL;
    }
    if (nvals != 0 && nvals != sc->npolylines)
        return cs_error_set(err, CS_ERR_INVALID, "mesh export: values must be given for all polylines or none");
    *with_values = nvals != 0;
    return CS_OK;
}

/* Frame (d1, d2) at vertex i: the end edge's at the ends, else the normalized average of the
 * two adjacent edges' (a mitre-like joint). */
static void vertex_frame(const cs_export_polyline *p, int64_t i, double d1[3], double d2[3])
{
    int64_t a = i > 0 ? i - 1 : 0, b = i < p->count - 1 ? i : p->count - 2;
    v3_add(p->d1 + 3 * a, p->d1 + 3 * b, d1);
    v3_add(p->d2 + 3 * a, p->d2 + 3 * b, d2);
    if (v3_normalize(d1) == 0) v3_copy(p->d1 + 3 * b, d1);
    if (v3_normalize(d2) == 0) v3_copy(p->d2 + 3 * b, d2);
}

/* Twice the signed area of the outline (u, v): positive when counter-clockwise. */
static double outline_area2(const double *outline, int m)
{
    double area = 0;
    for (int k = 0; k < m; ++k) {
        const double *u = outline + 2 * k, *w = outline + 2 * ((k + 1) % m);
        area += u[0] * w[1] - w[0] * u[1];
    }
    return area;
}

/* Outline winding for a polyline: +1 keeps the outline order, -1 reverses it, so that the
 * ring runs counter-clockwise about the polyline direction (outward quads, see below). */
static int winding(const double *outline, int m, const cs_export_polyline *p)
{
    double t[3], n[3];
    v3_sub(p->points + 3, p->points, t);
    v3_cross(p->d1, p->d2, n);
    return ((outline_area2(outline, m) > 0) == (v3_dot(n, t) > 0)) ? 1 : -1;
}

int csi_mesh_ring(const cs_export_polyline *p, int64_t j, const double *outline, int m, double scale, double *xyz,
                  double *side_normals)
{
    double d1[3], d2[3];
    vertex_frame(p, j, d1, d2);
    int w = winding(outline, m, p);
    /* the outward normal of ring edge a -> b is s (dv, -du) in (u, v), s = +1 when the ring runs
     * counter-clockwise in (u, v) (the outline's orientation, reversed when w < 0) */
    double sgn = (outline_area2(outline, m) > 0 ? 1 : -1) * w;
    for (int k = 0; k < m; ++k) {
        const double *uv = outline + 2 * (w > 0 ? k : m - 1 - k);
        double *x = xyz + 3 * k;
        v3_copy(p->points + 3 * j, x);
        v3_axpy(x, scale * uv[0], d1, x);
        v3_axpy(x, scale * uv[1], d2, x);
        if (side_normals) {
            const double *nx = outline + 2 * (w > 0 ? (k + 1) % m : (2 * m - 2 - k) % m);
            double du = nx[0] - uv[0], dv = nx[1] - uv[1], *n = side_normals + 3 * k;
            v3_set(n, 0, 0, 0);
            v3_axpy(n, sgn * dv, d1, n);
            v3_axpy(n, -sgn * du, d2, n);
            v3_normalize(n);
        }
    }
    return w;
}

cs_status csi_mesh_tube_faces(cs_atomic_file *f, int64_t base, int64_t n, int m, bool ply, cs_error *err)
{
    int64_t o = ply ? 0 : 1;
    const char *fq = ply ? "4 %lld %lld %lld %lld\n" : "f %lld %lld %lld %lld\n";
    cs_status st = CS_OK;
    for (int64_t j = 0; j + 1 < n && st == CS_OK; ++j)
        for (int k = 0; k < m && st == CS_OK; ++k) {
            int64_t a = base + j * m + k, b = base + j * m + (k + 1) % m;
            st = cs_atomic_printf(f, err, fq, (long long)(a + o), (long long)(b + o), (long long)(b + m + o),
                                  (long long)(a + m + o));
        }
    for (int cap = 0; cap < 2 && st == CS_OK; ++cap) {
        int64_t r = base + (cap ? (n - 1) * m : 0);
        st = ply ? cs_atomic_printf(f, err, "%d", m) : cs_atomic_printf(f, err, "f");
        for (int k = 0; k < m && st == CS_OK; ++k)
            st = cs_atomic_printf(f, err, " %lld", (long long)(r + (cap ? k : m - 1 - k) + o));
        if (st == CS_OK) st = cs_atomic_printf(f, err, "\n");
    }
    return st;
}

static cs_status write_mesh(cs_atomic_file *f, const cs_export_rods *sc, bool ply, bool with_values,
                            cs_error *err)
{
    int m = sc->outline_count;
    double scale = sc->outline_scale > 0 ? sc->outline_scale : 1.0;
    double lo = sc->value_min, hi = sc->value_max;
    if (with_values && !(lo < hi)) {
        lo = INFINITY, hi = -INFINITY;
        for (int64_t i = 0; i < sc->npolylines; ++i)
            for (int64_t k = 0; k < sc->polylines[i].count; ++k)
                lo = fmin(lo, sc->polylines[i].values[k]), hi = fmax(hi, sc->polylines[i].values[k]);
    }
    int64_t nv, nf;
    cs_export_rods_counts(sc, &nv, &nf);
    cs_status st;
    if (ply) {
        st = cs_atomic_printf(f, err, "ply\nformat ascii 1.0\ncomment cshell %s swept rods: %lld polylines\n"
                                      "element vertex %lld\nproperty float x\nproperty float y\nproperty float z\n",
                              cs_version(), (long long)sc->npolylines, (long long)nv);
        if (st == CS_OK && with_values)
            st = cs_atomic_printf(f, err, "property float %s\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n",
                             sc->value_name ? sc->value_name : "stress");
        if (st == CS_OK)
            st = cs_atomic_printf(f, err, "element face %lld\nproperty list uchar int vertex_indices\nend_header\n", (long long)nf);
        if (st == CS_OK && m > 255) return cs_error_set(err, CS_ERR_INVALID, "mesh export: PLY caps need an outline of at most 255 vertices");
    } else {
        st = cs_atomic_printf(f, err, "# cshell %s swept rods: %lld polylines, %lld vertices, %lld faces\n",
                              cs_version(), (long long)sc->npolylines, (long long)nv, (long long)nf);
    }
    /* vertices: ring k of vertex i at p_i + u_k d1 + v_k d2 */
    double *ring = cs_malloc(sizeof(double) * 3 * (size_t)m);
    if (!ring) return cs_error_set(err, CS_ERR_NOMEM, "mesh export: out of memory");
    for (int64_t i = 0; i < sc->npolylines && st == CS_OK; ++i) {
        const cs_export_polyline *p = &sc->polylines[i];
        for (int64_t j = 0; j < p->count; ++j) {
            csi_mesh_ring(p, j, sc->outline, m, scale, ring, NULL);
            unsigned char rgb[3] = {0, 0, 0};
            if (with_values) {
                double c[3], tt = hi > lo ? (p->values[j] - lo) / (hi - lo) : 0.5;
                cs_render_colormap(tt, c);
                for (int k = 0; k < 3; ++k) rgb[k] = (unsigned char)lround(255.0 * fmin(1.0, fmax(0.0, c[k])));
            }
            for (int k = 0; k < m; ++k) {
                const double *x = ring + 3 * k;
                if (!ply) st = cs_atomic_printf(f, err, "v %.9g %.9g %.9g\n", x[0], x[1], x[2]);
                else if (!with_values) st = cs_atomic_printf(f, err, "%.9g %.9g %.9g\n", x[0], x[1], x[2]);
                else
                    st = cs_atomic_printf(f, err, "%.9g %.9g %.9g %.9g %u %u %u\n", x[0], x[1], x[2], p->values[j],
                                          rgb[0], rgb[1], rgb[2]);
            }
        }
    }
    cs_free(ring);
    /* faces: with the ring counter-clockwise about t, (ring_i[k], ring_i[k+1], ring_i+1[k+1],
     * ring_i+1[k]) has normal e_θ × t = e_r (outward); the start cap runs clockwise (normal
     * -t), the end cap counter-clockwise (+t). OBJ indices are 1-based. */
    int64_t base = 0;
    for (int64_t i = 0; i < sc->npolylines && st == CS_OK; ++i) {
        int64_t n = sc->polylines[i].count;
        st = csi_mesh_tube_faces(f, base, n, m, ply, err);
        base += n * m;
    }
    return st;
}

cs_status cs_export_rods_mesh(const char *path, const cs_export_rods *scene, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "mesh export: path is NULL");
    size_t len = strlen(path);
    bool ply = len >= 4 && strcasecmp(path + len - 4, ".ply") == 0;
    bool obj = len >= 4 && strcasecmp(path + len - 4, ".obj") == 0;
    if (!ply && !obj) return cs_error_set(err, CS_ERR_INVALID, "mesh export: %s: the name must end in .obj or .ply", path);
    bool with_values = false;
    cs_status st = check_scene(scene, &with_values, err);
    if (st != CS_OK) return st;
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err ? err->status : CS_ERR_IO;
    st = write_mesh(f, scene, ply, with_values, err);
    if (st != CS_OK) {
        cs_atomic_abort(&f);
        return st;
    }
    return cs_atomic_commit(&f, err);
}

cs_status cs_export_linkage_mesh(const char *path, cs_linkage *lk, const double *q, const cs_section *section,
                                 const double *values, cs_error *err)
{
    if (!lk || !section) return cs_error_set(err, CS_ERR_INVALID, "linkage mesh export: linkage or section is NULL");
    const double *uv = NULL;
    int m = cs_section_outline(section, &uv);
    if (!q) q = cs_linkage_state(lk);
    int64_t ns = cs_linkage_nsegments(lk), total_v = 0, total_x = 0;
    if (ns < 1) return cs_error_set(err, CS_ERR_INVALID, "linkage mesh export: the linkage has no segments");
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        total_v += cs_rod_nvertices(rod), total_x += cs_rod_nvars(rod);
    }
    cs_export_polyline *pl = cs_calloc((size_t)ns, sizeof *pl);
    double *x = cs_malloc((size_t)total_x * sizeof(double));
    double *frames = cs_malloc((size_t)(6 * total_v) * sizeof(double));
    if (!pl || !x || !frames) {
        cs_free(pl), cs_free(x), cs_free(frames);
        return cs_error_set(err, CS_ERR_NOMEM, "linkage mesh export: out of memory");
    }
    cs_status st = CS_OK;
    int64_t ox = 0, ov = 0;
    for (int64_t s = 0; s < ns && st == CS_OK; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        int64_t nv = cs_rod_nvertices(rod);
        double *xs = x + ox, *d1 = frames + 6 * ov, *d2 = d1 + 3 * nv;
        if (!cs_linkage_rod_state(lk, q, s, xs)) {
            st = cs_error_set(err, CS_ERR_INVALID, "linkage mesh export: segment %lld has degenerate geometry",
                              (long long)s);
            break;
        }
        for (int64_t e = 0; e + 1 < nv; ++e) {
            double t[3];
            cs_rod_material_frame(rod, xs, e, t, d1 + 3 * e, d2 + 3 * e);
        }
        pl[s] = (cs_export_polyline){nv, xs, d1, d2, values ? values + ov : NULL};
        ox += cs_rod_nvars(rod), ov += nv;
    }
    if (st == CS_OK) {
        cs_export_rods sc = {.npolylines = ns, .polylines = pl, .outline_count = m, .outline = uv, .outline_scale = 1};
        st = cs_export_rods_mesh(path, &sc, err);
    }
    cs_free(pl), cs_free(x), cs_free(frames);
    return st;
}
