/* CAD exports of a deployed linkage state (design note in include/cshell/deployed_export.h;
 * the files in docs/formats.md "Deployed-state exports"). */
#include "cshell/deployed_export.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/render.h"
#include "cshell/stress.h"
#include "geom/vec3.h"
#include "io/dxf_write.h"
#include "io/text_buf.h"
#include "render/mesh_internal.h"

void cs_deployed_free(cs_deployed *d)
{
    if (!d) return;
    for (int64_t b = 0; d->beams && b < d->nbeams; ++b) {
        cs_deployed_beam *bm = &d->beams[b];
        cs_free(bm->points), cs_free(bm->d1), cs_free(bm->d2), cs_free(bm->values);
    }
    cs_free(d->beams), cs_free(d->joint_positions), cs_free(d->joint_normals), cs_free(d->joint_angles);
    cs_free(d->outline);
    memset(d, 0, sizeof *d);
}

/* ---------------------------------------------------------------------------------- */
/* Beams from segments */

/* Append segment s (rod state x, nv vertices, its values or NULL) to beam bm (room reserved): the
 * first segment whole; a later one from its joint edge on, when that edge is the beam's last one
 * (the shared joint edge, kept once and split at its midpoint, the larger value at its ends). */
static void append_segment(cs_deployed_beam *bm, const cs_rod *rod, const double *x, const double *vals)
{
    int64_t nv = cs_rod_nvertices(rod), start = 0;
    double t[3];
    if (bm->count >= 2) {
        const double *a = bm->points + 3 * (bm->count - 2), *b = bm->points + 3 * (bm->count - 1);
        double ext = fmax(v3_norm(a), v3_norm(b)) + 1, da[3], db[3];
        v3_sub(a, x, da), v3_sub(b, x + 3, db);
        if (v3_norm(da) <= 1e-9 * ext && v3_norm(db) <= 1e-9 * ext) {
            /* the shared joint edge: split it at the midpoint, which takes the edge's frame */
            double mid[3], *last = bm->points + 3 * (bm->count - 1);
            v3_add(a, b, mid), v3_scale(mid, 0.5, mid);
            double vb = bm->values ? fmax(bm->values[bm->count - 1], vals[1]) : 0;
            if (bm->values) bm->values[bm->count - 2] = fmax(bm->values[bm->count - 2], vals[0]);
            v3_copy(last, bm->points + 3 * bm->count); /* the end moves one on */
            v3_copy(mid, last);
            v3_copy(bm->d1 + 3 * (bm->count - 2), bm->d1 + 3 * (bm->count - 1));
            v3_copy(bm->d2 + 3 * (bm->count - 2), bm->d2 + 3 * (bm->count - 1));
            if (bm->values) {
                bm->values[bm->count - 1] = 0.5 * (bm->values[bm->count - 2] + vb);
                bm->values[bm->count] = vb;
            }
            bm->count += 1;
            start = 2;
        }
    }
    for (int64_t i = start; i < nv; ++i) {
        int64_t k = bm->count;
        v3_copy(x + 3 * i, bm->points + 3 * k);
        if (bm->values) bm->values[k] = vals[i];
        if (k >= 1) {
            /* the edge ending at vertex i: the rod's edge i - 1, or the joint edge after a split */
            int64_t e = i >= 1 ? i - 1 : 0;
            cs_rod_material_frame(rod, x, e, t, bm->d1 + 3 * (k - 1), bm->d2 + 3 * (k - 1));
        }
        bm->count += 1;
    }
}

/* A closed rod's beam ends on the joint edge it starts with (its closing joint, include/cshell/linkage.h):
 * both ends move to that edge's midpoint, so that the centreline closes there (first point = last)
 * instead of overlapping itself by one edge. */
static void close_ring(cs_deployed_beam *bm)
{
    int64_t n = bm->count;
    if (n < 4) return;
    const double *a = bm->points, *b = bm->points + 3, *c = bm->points + 3 * (n - 2), *e = bm->points + 3 * (n - 1);
    double ext = fmax(v3_norm(a), v3_norm(b)) + 1, da[3], db[3], mid[3];
    v3_sub(a, c, da), v3_sub(b, e, db);
    if (!(v3_norm(da) <= 1e-9 * ext && v3_norm(db) <= 1e-9 * ext)) return;
    v3_add(a, b, mid), v3_scale(mid, 0.5, mid);
    v3_copy(mid, bm->points), v3_copy(mid, bm->points + 3 * (n - 1));
    if (bm->values) bm->values[0] = bm->values[n - 1] = fmax(bm->values[0], bm->values[n - 1]);
}

static cs_status beams_from_linkage(cs_linkage *lk, const double *values, cs_deployed *d, cs_error *err)
{
    int64_t nr = cs_linkage_nrods(lk), ns = cs_linkage_nsegments(lk);
    d->beams = cs_calloc((size_t)(nr > 0 ? nr : 1), sizeof *d->beams);
    int64_t *room = cs_calloc((size_t)(nr > 0 ? nr : 1), sizeof(int64_t));
    int64_t maxx = 0;
    if (!d->beams || !room) {
        cs_free(room);
        return cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    d->nbeams = nr;
    for (int64_t s = 0; s < ns; ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        room[info.rod] += cs_rod_nvertices(rod) + 1;
        d->beams[info.rod].family = info.family;
        d->beams[info.rod].rod = info.rod;
        if (cs_rod_nvars(rod) > maxx) maxx = cs_rod_nvars(rod);
    }
    cs_status st = CS_OK;
    for (int64_t r = 0; r < nr && st == CS_OK; ++r) {
        cs_deployed_beam *bm = &d->beams[r];
        size_t n = (size_t)room[r];
        bm->points = cs_malloc(sizeof(double) * 3 * n);
        bm->d1 = cs_malloc(sizeof(double) * 3 * n);
        bm->d2 = cs_malloc(sizeof(double) * 3 * n);
        if (values) bm->values = cs_malloc(sizeof(double) * n);
        if (!bm->points || !bm->d1 || !bm->d2 || (values && !bm->values))
            st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    double *x = st == CS_OK ? cs_malloc(sizeof(double) * (size_t)(maxx > 0 ? maxx : 1)) : NULL;
    if (st == CS_OK && !x) st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    const double *q = cs_linkage_state(lk);
    for (int64_t s = 0, ov = 0; s < ns && st == CS_OK; ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        if (!cs_linkage_rod_state(lk, q, s, x)) {
            st = cs_error_set(err, CS_ERR_INVALID, "deployed export: segment %" PRId64 " has degenerate geometry", s);
            break;
        }
        append_segment(&d->beams[info.rod], rod, x, values ? values + ov : NULL);
        ov += cs_rod_nvertices(rod);
    }
    cs_free(x), cs_free(room);
    if (st != CS_OK) return st;
    for (int64_t r = 0; r < nr; ++r) close_ring(&d->beams[r]);
    /* names: family letter and number within the family in rod order; then A before B */
    int64_t number[2] = {0, 0};
    for (int64_t r = 0; r < nr; ++r) {
        cs_deployed_beam *bm = &d->beams[r];
        snprintf(bm->name, sizeof bm->name, "%c%" PRId64, bm->family ? 'B' : 'A', ++number[bm->family ? 1 : 0]);
    }
    cs_deployed_beam *sorted = cs_malloc(sizeof *sorted * (size_t)(nr > 0 ? nr : 1));
    if (!sorted) return cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    int64_t k = 0;
    for (int f = 0; f < 2; ++f)
        for (int64_t r = 0; r < nr; ++r)
            if ((d->beams[r].family ? 1 : 0) == f) sorted[k++] = d->beams[r];
    cs_free(d->beams);
    d->beams = sorted;
    return CS_OK;
}

cs_status cs_deployed_from_linkage(cs_linkage *lk, const cs_section *section, const double *values,
                                   cs_deployed *out, cs_error *err)
{
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "deployed export: out is NULL");
    memset(out, 0, sizeof *out);
    if (!lk || !section) return cs_error_set(err, CS_ERR_INVALID, "deployed export: linkage or section is NULL");
    if (cs_linkage_nsegments(lk) < 1)
        return cs_error_set(err, CS_ERR_INVALID, "deployed export: the linkage has no segments");
    int64_t nvals = cs_linkage_von_mises_count(lk);
    if (values && !cs_all_finite(values, (size_t)nvals))
        return cs_error_set(err, CS_ERR_INVALID, "deployed export: the values contain NaN or Inf");
    const double *uv = NULL;
    int m = cs_section_outline(section, &uv);
    if (m < 3) return cs_error_set(err, CS_ERR_INVALID, "deployed export: the section has no outline");
    int64_t nj = cs_linkage_njoints(lk);
    size_t njs = (size_t)(nj > 0 ? nj : 1);
    out->outline_count = m;
    out->outline = cs_malloc(sizeof(double) * 2 * (size_t)m);
    out->njoints = nj;
    out->joint_positions = cs_malloc(sizeof(double) * 3 * njs);
    out->joint_normals = cs_malloc(sizeof(double) * 3 * njs);
    out->joint_angles = cs_malloc(sizeof(double) * njs);
    cs_status st = CS_OK;
    if (!out->outline || !out->joint_positions || !out->joint_normals || !out->joint_angles)
        st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    if (st == CS_OK) {
        memcpy(out->outline, uv, sizeof(double) * 2 * (size_t)m);
        const double *q = cs_linkage_state(lk);
        for (int64_t j = 0; j < nj; ++j) {
            double ta[3], tb[3];
            memcpy(out->joint_positions + 3 * j, q + cs_linkage_joint_var(lk, j), sizeof(double) * 3);
            cs_linkage_joint_frame(lk, q, j, ta, tb, out->joint_normals + 3 * j);
            v3_normalize(out->joint_normals + 3 * j);
        }
        cs_linkage_opening_angles(lk, q, out->joint_angles);
        st = beams_from_linkage(lk, values, out, err);
    }
    if (st != CS_OK) {
        cs_deployed_free(out);
        return st;
    }
    out->value_min = 0, out->value_max = 0;
    for (int64_t k = 0; values && k < nvals; ++k) out->value_max = fmax(out->value_max, values[k]);
    return CS_OK;
}

void cs_deployed_beam_counts(const cs_deployed *d, int64_t beam, int64_t *nvertices, int64_t *nfaces)
{
    CS_ASSERT(d && beam >= 0 && beam < d->nbeams);
    int64_t n = d->beams[beam].count, m = d->outline_count;
    if (nvertices) *nvertices = n * m;
    if (nfaces) *nfaces = (n - 1) * m + 2;
}

/* The beam as a polyline of the tube sweep. */
static cs_export_polyline beam_polyline(const cs_deployed_beam *bm)
{
    return (cs_export_polyline){bm->count, bm->points, bm->d1, bm->d2, bm->values};
}

static cs_status check_deployed(const cs_deployed *d, const char *path, cs_error *err)
{
    if (!d || !path) return cs_error_set(err, CS_ERR_INVALID, "deployed export: state or path is NULL");
    if (d->nbeams < 1 || !d->beams || d->outline_count < 3 || !d->outline)
        return cs_error_set(err, CS_ERR_INVALID, "%s: the deployed state has no beams or no outline", path);
    for (int64_t b = 0; b < d->nbeams; ++b)
        if (d->beams[b].count < 2)
            return cs_error_set(err, CS_ERR_INVALID, "%s: beam %s has fewer than 2 points", path, d->beams[b].name);
    return CS_OK;
}

/* Open path after the checks; NULL with err set. */
static cs_atomic_file *open_checked(const cs_deployed *d, const char *path, cs_error *err)
{
    if (check_deployed(d, path, err) != CS_OK) return NULL;
    return cs_atomic_open(path, err);
}

/* Commit f, or abort it when st is a failure. */
static cs_status finish(cs_atomic_file *f, cs_status st, cs_error *err)
{
    if (st != CS_OK) {
        cs_atomic_abort(&f);
        return st;
    }
    return cs_atomic_commit(&f, err);
}

/* ---------------------------------------------------------------------------------- */
/* OBJ */

cs_status cs_deployed_write_obj(const cs_deployed *d, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL */
    if (!err) cs_error_clear(&scratch), err = &scratch;
    cs_atomic_file *f = open_checked(d, path, err);
    if (!f) return err->status;
    int m = d->outline_count;
    double *ring = cs_malloc(sizeof(double) * 3 * (size_t)m);
    if (!ring) {
        cs_atomic_abort(&f);
        return cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    cs_status st = cs_atomic_printf(f, err, "# cshell %s deployed state: %" PRId64 " beams, %" PRId64 " joints, metres\n",
                                    cs_version(), d->nbeams, d->njoints);
    int64_t base = 0; /* vertices written so far */
    for (int64_t b = 0; b < d->nbeams && st == CS_OK; ++b) {
        const cs_deployed_beam *bm = &d->beams[b];
        cs_export_polyline p = beam_polyline(bm);
        st = cs_atomic_printf(f, err, "g %s\n", bm->name);
        for (int64_t j = 0; j < bm->count && st == CS_OK; ++j) {
            csi_mesh_ring(&p, j, d->outline, m, 1, ring, NULL);
            for (int k = 0; k < m && st == CS_OK; ++k)
                st = cs_atomic_printf(f, err, "v %.9g %.9g %.9g\n", ring[3 * k], ring[3 * k + 1], ring[3 * k + 2]);
        }
        if (st == CS_OK) st = csi_mesh_tube_faces(f, base, bm->count, m, false, err);
        base += bm->count * m;
    }
    cs_free(ring);
    for (int64_t b = 0; b < d->nbeams && st == CS_OK; ++b) {
        const cs_deployed_beam *bm = &d->beams[b];
        st = cs_atomic_printf(f, err, "g %s_centerline\n", bm->name);
        for (int64_t j = 0; j < bm->count && st == CS_OK; ++j)
            st = cs_atomic_printf(f, err, "v %.9g %.9g %.9g\n", bm->points[3 * j], bm->points[3 * j + 1],
                                  bm->points[3 * j + 2]);
        if (st == CS_OK) st = cs_atomic_printf(f, err, "l");
        for (int64_t j = 0; j < bm->count && st == CS_OK; ++j)
            st = cs_atomic_printf(f, err, " %" PRId64, base + j + 1);
        if (st == CS_OK) st = cs_atomic_printf(f, err, "\n");
        base += bm->count;
    }
    if (st == CS_OK && d->njoints > 0) st = cs_atomic_printf(f, err, "g joints\n");
    for (int64_t j = 0; j < d->njoints && st == CS_OK; ++j) {
        const double *p = d->joint_positions + 3 * j;
        st = cs_atomic_printf(f, err, "v %.9g %.9g %.9g\n", p[0], p[1], p[2]);
    }
    if (st == CS_OK && d->njoints > 0) st = cs_atomic_printf(f, err, "p");
    for (int64_t j = 0; j < d->njoints && st == CS_OK; ++j)
        st = cs_atomic_printf(f, err, " %" PRId64, base + j + 1);
    if (st == CS_OK && d->njoints > 0) st = cs_atomic_printf(f, err, "\n");
    return finish(f, st, err);
}

/* ---------------------------------------------------------------------------------- */
/* DXF */

cs_status cs_deployed_write_dxf(const cs_deployed *d, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL */
    if (!err) cs_error_clear(&scratch), err = &scratch;
    cs_atomic_file *f = open_checked(d, path, err);
    if (!f) return err->status;
    const double mm = 1000;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    int64_t most = 0;
    for (int64_t b = 0; b < d->nbeams; ++b) {
        const cs_deployed_beam *bm = &d->beams[b];
        if (bm->count > most) most = bm->count;
        for (int64_t j = 0; j < bm->count; ++j)
            for (int c = 0; c < 3; ++c)
                lo[c] = fmin(lo[c], mm * bm->points[3 * j + c]), hi[c] = fmax(hi[c], mm * bm->points[3 * j + c]);
    }
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)most);
    if (!pts) {
        cs_atomic_abort(&f);
        return cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    char comment[160];
    snprintf(comment, sizeof comment, "cshell %s deployed state: %" PRId64 " beams, %" PRId64 " joints, millimetres, z up",
             cs_version(), d->nbeams, d->njoints);
    csi_dxf_begin(f, err, comment, 4, lo, hi, 4);
    /* AutoCAD colour indices: 7 white/black, 5 blue, 1 red, 3 green */
    csi_dxf_layer(f, err, "0", 7);
    csi_dxf_layer(f, err, "FAMILY_A", 5);
    csi_dxf_layer(f, err, "FAMILY_B", 1);
    csi_dxf_layer(f, err, "JOINTS", 3);
    csi_dxf_entities(f, err);
    for (int64_t b = 0; b < d->nbeams; ++b) {
        const cs_deployed_beam *bm = &d->beams[b];
        for (int64_t j = 0; j < 3 * bm->count; ++j) pts[j] = mm * bm->points[j];
        csi_dxf_polyline(f, err, bm->family ? "FAMILY_B" : "FAMILY_A", pts, bm->count, 3, false);
    }
    for (int64_t j = 0; j < d->njoints; ++j) {
        double p[3];
        v3_scale(d->joint_positions + 3 * j, mm, p);
        csi_dxf_point(f, err, "JOINTS", p);
    }
    csi_dxf_end(f, err);
    cs_free(pts);
    return cs_atomic_commit(&f, err); /* a failed write above sticks in f and fails the commit */
}

/* ---------------------------------------------------------------------------------- */
/* joints.csv */

cs_status cs_deployed_write_joints_csv(const cs_deployed *d, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL */
    if (!err) cs_error_clear(&scratch), err = &scratch;
    cs_atomic_file *f = open_checked(d, path, err);
    if (!f) return err->status;
    cs_status st = cs_atomic_printf(f, err, "joint,x,y,z,nx,ny,nz,opening_angle_deg\n");
    for (int64_t j = 0; j < d->njoints && st == CS_OK; ++j) {
        const double *p = d->joint_positions + 3 * j, *n = d->joint_normals + 3 * j;
        st = cs_atomic_printf(f, err, "%" PRId64 ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", j, p[0], p[1], p[2],
                              n[0], n[1], n[2], d->joint_angles[j] / CS_DEG);
    }
    return finish(f, st, err);
}

/* ---------------------------------------------------------------------------------- */
/* glTF 2.0 binary (Khronos glTF 2.0 specification, "GLB File Format Specification") */

/* A growing byte buffer of the BIN chunk (little-endian). */
typedef struct bytes {
    unsigned char *b;
    size_t n, cap;
    bool failed;
} bytes;

static void bytes_reserve(bytes *o, size_t more)
{
    if (o->failed || o->n + more <= o->cap) return;
    size_t cap = o->cap ? o->cap : 4096;
    while (cap < o->n + more) cap *= 2;
    unsigned char *nb = cs_realloc(o->b, cap);
    if (!nb) {
        o->failed = true;
        return;
    }
    o->b = nb, o->cap = cap;
}

static void put_u32(bytes *o, uint32_t v)
{
    bytes_reserve(o, 4);
    if (o->failed) return;
    for (int k = 0; k < 4; ++k) o->b[o->n++] = (unsigned char)(v >> (8 * k));
}

static void put_f32(bytes *o, double v)
{
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    put_u32(o, u);
}

/* sRGB component to linear (glTF's COLOR_0 is linear; the colour map is sRGB, like the PNGs). */
static double srgb_linear(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }

/* Triangles of the outline polygon (indices into it, 3 (m - 2)) by ear clipping: a convex corner
 * whose triangle holds no other vertex is cut off, until three are left (any simple polygon,
 * e.g. an L-shape). A degenerate remainder is closed as a fan. */
static void outline_triangles(const double *uv, int m, int *tri, int *idx)
{
    double area = 0;
    for (int k = 0; k < m; ++k) {
        const double *a = uv + 2 * k, *b = uv + 2 * ((k + 1) % m);
        area += a[0] * b[1] - b[0] * a[1];
    }
    double s = area >= 0 ? 1 : -1;
    int n = m, nt = 0;
    for (int k = 0; k < m; ++k) idx[k] = k;
    while (n > 3) {
        bool cut = false;
        for (int i = 0; i < n && !cut; ++i) {
            int ia = idx[(i + n - 1) % n], ib = idx[i], ic = idx[(i + 1) % n];
            const double *a = uv + 2 * ia, *b = uv + 2 * ib, *c = uv + 2 * ic;
            double cr = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if (s * cr <= 0) continue;
            bool inside = false;
            for (int k = 0; k < n && !inside; ++k) {
                int ip = idx[k];
                if (ip == ia || ip == ib || ip == ic) continue;
                const double *p = uv + 2 * ip;
                double w0 = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
                double w1 = (c[0] - b[0]) * (p[1] - b[1]) - (c[1] - b[1]) * (p[0] - b[0]);
                double w2 = (a[0] - c[0]) * (p[1] - c[1]) - (a[1] - c[1]) * (p[0] - c[0]);
                inside = s * w0 >= 0 && s * w1 >= 0 && s * w2 >= 0;
            }
            if (inside) continue;
            tri[3 * nt] = ia, tri[3 * nt + 1] = ib, tri[3 * nt + 2] = ic, ++nt;
            memmove(idx + i, idx + i + 1, sizeof(int) * (size_t)(n - i - 1));
            --n, cut = true;
        }
        if (!cut) break;
    }
    for (int k = 1; k + 1 < n; ++k) tri[3 * nt] = idx[0], tri[3 * nt + 1] = idx[k], tri[3 * nt + 2] = idx[k + 1], ++nt;
}

/* Vertices per beam of the glTF tube: two per ring point (one per adjacent side, so that corners
 * stay sharp) and m per cap. */
static int64_t glb_vertices(int64_t n, int m) { return 2 * m * n + 2 * m; }
static int64_t glb_indices(int64_t n, int m) { return 6 * (int64_t)m * (n - 1) + 6 * (m - 2); }

/* One beam's attributes (positions, normals, colours) and indices appended to the streams; box:
 * its position bounds. The sides of ring j: vertex 2k at ring point k and 2k + 1 at point k + 1,
 * both with side k's normal, blended with the neighbouring side's where they turn by less than
 * 30 degrees (a smooth outline stays smooth). */
static void glb_beam(const cs_deployed *d, const cs_deployed_beam *bm, const int *tri, bytes *pos, bytes *nrm,
                     bytes *col, bytes *idx, double box[6], double *ring, double *sn)
{
    int m = d->outline_count;
    cs_export_polyline p = beam_polyline(bm);
    double range = d->value_max - d->value_min;
    const double cos30 = 0.8660254037844387;
    for (int c = 0; c < 3; ++c) box[c] = INFINITY, box[3 + c] = -INFINITY;
    for (int64_t j = 0; j < bm->count; ++j) {
        csi_mesh_ring(&p, j, d->outline, m, 1, ring, sn);
        double rgb[3] = {1, 1, 1};
        if (bm->values) cs_render_colormap(range > 0 ? (bm->values[j] - d->value_min) / range : 0, rgb);
        for (int k = 0; k < m; ++k)
            for (int e = 0; e < 2; ++e) {
                int pt = (k + e) % m, nb = e ? (k + 1) % m : (k + m - 1) % m;
                const double *x = ring + 3 * pt;
                double n[3];
                v3_copy(sn + 3 * k, n);
                if (v3_dot(sn + 3 * k, sn + 3 * nb) > cos30) v3_add(n, sn + 3 * nb, n), v3_normalize(n);
                for (int c = 0; c < 3; ++c) {
                    put_f32(pos, x[c]), put_f32(nrm, n[c]), put_f32(col, srgb_linear(rgb[c]));
                    box[c] = fmin(box[c], (float)x[c]), box[3 + c] = fmax(box[3 + c], (float)x[c]);
                }
            }
    }
    /* caps: the end rings again, normals along -t (start) and +t (end) */
    for (int cap = 0; cap < 2; ++cap) {
        int64_t j = cap ? bm->count - 1 : 0, e = cap ? bm->count - 2 : 0;
        csi_mesh_ring(&p, j, d->outline, m, 1, ring, NULL);
        double t[3];
        v3_sub(bm->points + 3 * (e + 1), bm->points + 3 * e, t);
        v3_normalize(t);
        if (!cap) v3_scale(t, -1, t);
        double rgb[3] = {1, 1, 1};
        if (bm->values) cs_render_colormap(range > 0 ? (bm->values[j] - d->value_min) / range : 0, rgb);
        for (int k = 0; k < m; ++k)
            for (int c = 0; c < 3; ++c)
                put_f32(pos, ring[3 * k + c]), put_f32(nrm, t[c]), put_f32(col, srgb_linear(rgb[c]));
    }
    int64_t n = bm->count;
    for (int64_t j = 0; j + 1 < n; ++j)
        for (int k = 0; k < m; ++k) {
            uint32_t a = (uint32_t)(2 * m * j + 2 * k), b = a + 1, c = b + (uint32_t)(2 * m), dd = a + (uint32_t)(2 * m);
            put_u32(idx, a), put_u32(idx, b), put_u32(idx, c);
            put_u32(idx, a), put_u32(idx, c), put_u32(idx, dd);
        }
    /* cap triangles, each turned to face its cap's normal; ring point k is outline vertex k or
     * m - 1 - k (csi_mesh_ring's order), so map the outline's triangles through the ring */
    for (int cap = 0; cap < 2; ++cap) {
        int64_t j = cap ? n - 1 : 0, e = cap ? n - 2 : 0;
        double t[3];
        v3_sub(bm->points + 3 * (e + 1), bm->points + 3 * e, t);
        if (!cap) v3_scale(t, -1, t);
        int w = csi_mesh_ring(&p, j, d->outline, m, 1, ring, NULL);
        uint32_t first = (uint32_t)(2 * m * n + (int64_t)cap * m);
        for (int k = 0; k < m - 2; ++k) {
            int r[3];
            for (int c = 0; c < 3; ++c) r[c] = w > 0 ? tri[3 * k + c] : m - 1 - tri[3 * k + c];
            double a[3], b[3], cr[3];
            v3_sub(ring + 3 * r[1], ring + 3 * r[0], a), v3_sub(ring + 3 * r[2], ring + 3 * r[0], b);
            v3_cross(a, b, cr);
            if (v3_dot(cr, t) < 0) {
                int sw = r[1];
                r[1] = r[2], r[2] = sw;
            }
            for (int c = 0; c < 3; ++c) put_u32(idx, first + (uint32_t)r[c]);
        }
    }
}

/* One accessor of the JSON (count elements of type into bufferView view at offset). */
static void glb_accessor(csi_text_buf *js, bool comma, int view, size_t offset, int component, int64_t count,
                         const char *type, const double *box)
{
    csi_text_put(js, "%s{\"bufferView\":%d,\"byteOffset\":%zu,\"componentType\":%d,\"count\":%" PRId64 ",\"type\":\"%s\"",
                 comma ? "," : "", view, offset, component, count, type);
    if (box) {
        csi_text_put(js, ",\"min\":[");
        for (int c = 0; c < 3; ++c) csi_text_put(js, c ? "," : ""), csi_text_exact(js, box[c]);
        csi_text_put(js, "],\"max\":[");
        for (int c = 0; c < 3; ++c) csi_text_put(js, c ? "," : ""), csi_text_exact(js, box[3 + c]);
        csi_text_put(js, "]");
    }
    csi_text_put(js, "}");
}

/* The chunks into one GLB file: header (magic, version 2, length), JSON chunk padded with spaces,
 * BIN chunk padded with zeros, both to 4 bytes. */
static cs_status glb_file(const char *path, const char *json, size_t jn, const bytes *bin, cs_error *err)
{
    size_t jpad = (4 - jn % 4) % 4, bpad = (4 - bin->n % 4) % 4;
    size_t total = 12 + 8 + jn + jpad + 8 + bin->n + bpad;
    if (total > UINT32_MAX) return cs_error_set(err, CS_ERR_INVALID, "%s: the glTF file would exceed 4 GiB", path);
    bytes h = {0};
    put_u32(&h, 0x46546C67u), put_u32(&h, 2), put_u32(&h, (uint32_t)total);
    put_u32(&h, (uint32_t)(jn + jpad)), put_u32(&h, 0x4E4F534Au);
    if (h.failed) return cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) {
        cs_free(h.b);
        return err->status;
    }
    cs_status st = cs_atomic_write(f, h.b, h.n, err);
    if (st == CS_OK) st = cs_atomic_write(f, json, jn, err);
    if (st == CS_OK) st = cs_atomic_write(f, "   ", jpad, err);
    h.n = 0;
    put_u32(&h, (uint32_t)(bin->n + bpad)), put_u32(&h, 0x004E4942u);
    if (st == CS_OK) st = cs_atomic_write(f, h.b, h.n, err);
    if (st == CS_OK) st = cs_atomic_write(f, bin->b, bin->n, err);
    if (st == CS_OK) st = cs_atomic_write(f, "\0\0\0", bpad, err);
    cs_free(h.b);
    return finish(f, st, err);
}

cs_status cs_deployed_write_glb(const cs_deployed *d, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL */
    if (!err) cs_error_clear(&scratch), err = &scratch;
    cs_status st = check_deployed(d, path, err);
    if (st != CS_OK) return st;
    int m = d->outline_count;
    bool colour = true; /* COLOR_0 always: the values' colours, or white without values */
    for (int64_t b = 0; b < d->nbeams; ++b) colour &= d->beams[b].values != NULL;
    bytes pos = {0}, nrm = {0}, col = {0}, idx = {0};
    double *ring = cs_malloc(sizeof(double) * 6 * (size_t)m), *box = cs_malloc(sizeof(double) * 6 * (size_t)d->nbeams);
    int *tri = cs_malloc(sizeof(int) * 4 * (size_t)m);
    csi_text_buf js = {0};
    if (!ring || !box || !tri) st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    if (st == CS_OK) {
        outline_triangles(d->outline, m, tri, tri + 3 * m);
        for (int64_t b = 0; b < d->nbeams; ++b)
            glb_beam(d, &d->beams[b], tri, &pos, &nrm, &col, &idx, box + 6 * b, ring, ring + 3 * m);
        if (pos.failed || nrm.failed || col.failed || idx.failed)
            st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    if (st == CS_OK) {
        /* the BIN chunk: positions, normals, colours (float32), indices (uint32), each 4-aligned */
        size_t o_nrm = pos.n, o_col = o_nrm + nrm.n, o_idx = o_col + col.n;
        csi_text_put(&js, "{\"asset\":{\"version\":\"2.0\",\"generator\":\"cshell %s\"},\"scene\":0,", cs_version());
        csi_text_put(&js, "\"scenes\":[{\"name\":\"deployed\",\"nodes\":[0],\"extras\":{\"value_min\":");
        csi_text_exact(&js, d->value_min);
        csi_text_put(&js, ",\"value_max\":");
        csi_text_exact(&js, d->value_max);
        /* z up to y up: −90 degrees about x, quaternion (x, y, z, w) */
        csi_text_put(&js, "}}],\"nodes\":[{\"name\":\"cshell\",\"rotation\":[-0.70710678118654757,0,0,"
                          "0.70710678118654757],\"children\":[");
        for (int64_t b = 0; b < d->nbeams; ++b) csi_text_put(&js, "%s%" PRId64, b ? "," : "", b + 1);
        csi_text_put(&js, "]}");
        for (int64_t b = 0; b < d->nbeams; ++b) {
            csi_text_put(&js, ",{\"name\":");
            csi_text_string(&js, d->beams[b].name);
            csi_text_put(&js, ",\"mesh\":%" PRId64 "}", b);
        }
        csi_text_put(&js, "],\"meshes\":[");
        const int per = 4;
        for (int64_t b = 0; b < d->nbeams; ++b) {
            int64_t a = per * b;
            csi_text_put(&js, "%s{\"name\":", b ? "," : "");
            csi_text_string(&js, d->beams[b].name);
            csi_text_put(&js, ",\"primitives\":[{\"attributes\":{\"POSITION\":%" PRId64 ",\"NORMAL\":%" PRId64, a, a + 1);
            csi_text_put(&js, ",\"COLOR_0\":%" PRId64, a + 3);
            csi_text_put(&js, "},\"indices\":%" PRId64 ",\"material\":0,\"mode\":4}]}", a + 2);
        }
        csi_text_put(&js, "],\"materials\":[{\"name\":\"%s\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[%s,1],"
                          "\"metallicFactor\":0,\"roughnessFactor\":0.8}}],\"accessors\":[",
                     colour ? "stress" : "beam", colour ? "1,1,1" : "0.6,0.6,0.6");
        size_t ov = 0, oi = 0;
        for (int64_t b = 0; b < d->nbeams; ++b) {
            int64_t nv = glb_vertices(d->beams[b].count, m), ni = glb_indices(d->beams[b].count, m);
            glb_accessor(&js, b > 0, 0, ov, 5126, nv, "VEC3", box + 6 * b);
            glb_accessor(&js, true, 1, ov, 5126, nv, "VEC3", NULL);
            glb_accessor(&js, true, 3, oi, 5125, ni, "SCALAR", NULL);
            glb_accessor(&js, true, 2, ov, 5126, nv, "VEC3", NULL);
            ov += 12 * (size_t)nv, oi += 4 * (size_t)ni;
        }
        csi_text_put(&js, "],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":%zu,\"target\":34962},"
                          "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34962},"
                          "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34962},"
                          "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"target\":34963}],",
                     pos.n, o_nrm, nrm.n, o_col, col.n, o_idx, idx.n);
        csi_text_put(&js, "\"buffers\":[{\"byteLength\":%zu}]}", o_idx + idx.n);
        if (js.failed) st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    bytes bin = {0};
    if (st == CS_OK) {
        bytes_reserve(&bin, pos.n + nrm.n + col.n + idx.n);
        if (bin.failed) st = cs_error_set(err, CS_ERR_NOMEM, "deployed export: out of memory");
    }
    if (st == CS_OK) {
        const bytes *parts[4] = {&pos, &nrm, &col, &idx};
        for (int k = 0; k < 4; ++k)
            memcpy(bin.b + bin.n, parts[k]->b, parts[k]->n), bin.n += parts[k]->n;
        st = glb_file(path, js.s, js.n, &bin, err);
    }
    cs_free(bin.b), cs_free(pos.b), cs_free(nrm.b), cs_free(col.b), cs_free(idx.b);
    cs_free(ring), cs_free(box), cs_free(tri), cs_free(js.s);
    return st;
}

cs_status cs_deployed_export(cs_linkage *lk, const cs_section *section, const double *values, const char *obj_path,
                             const char *dxf_path, const char *glb_path, const char *joints_csv_path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: the writers report their status in it */
    if (!err) cs_error_clear(&scratch), err = &scratch;
    cs_deployed d;
    cs_status st = cs_deployed_from_linkage(lk, section, values, &d, err);
    cs_status (*const write[4])(const cs_deployed *, const char *, cs_error *) = {
        cs_deployed_write_obj, cs_deployed_write_dxf, cs_deployed_write_glb, cs_deployed_write_joints_csv};
    const char *paths[4] = {obj_path, dxf_path, glb_path, joints_csv_path};
    int done = 0;
    for (; done < 4 && st == CS_OK; ++done)
        if (paths[done]) st = write[done](&d, paths[done], err);
    /* a failure leaves none of the set: the files written before it are removed */
    for (int k = 0; st != CS_OK && k + 1 < done; ++k)
        if (paths[k]) remove(paths[k]);
    cs_deployed_free(&d);
    return st;
}
