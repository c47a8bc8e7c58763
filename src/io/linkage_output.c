/* Building a linkage from a loaded file with its saved state restored, and writing a linkage
 * with its current state as "cshell.linkage/1" (design note in include/cshell/linkage_format.h). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/linkage_format.h"
#include "geom/vec3.h"
#include "io/cables_format.h"
#include "io/linkage_format_internal.h"

/* ---------------------------------------------------------------------------------- */
/* Frames */

/* Joint frame at q: bisector tangent of rods A and B, and the normal (6 entries). */
static void lo_joint_frame(const cs_linkage *lk, const double *q, int64_t j, double out[6])
{
    double ta[3], tb[3], n[3], t[3];
    cs_linkage_joint_frame(lk, q, j, ta, tb, n);
    v3_add(ta, tb, t);
    v3_normalize(t);
    v3_copy(t, out), v3_copy(n, out + 3);
}

/* Rotation vector of the rotation taking frame a (t, n) to frame b (t, n). */
static void lo_frame_rotation(const double a[6], const double b[6], double w[3])
{
    double fa[3][3], fb[3][3], R[3][3];
    for (int k = 0; k < 3; ++k) fa[k][0] = a[k], fa[k][1] = a[3 + k], fb[k][0] = b[k], fb[k][1] = b[3 + k];
    double ca[3] = {fa[0][0], fa[1][0], fa[2][0]}, na[3] = {fa[0][1], fa[1][1], fa[2][1]}, ba[3];
    double cb[3] = {fb[0][0], fb[1][0], fb[2][0]}, nb[3] = {fb[0][1], fb[1][1], fb[2][1]}, bb[3];
    /* re-orthonormalize (n ⟂ t) */
    v3_normalize(ca), v3_axpy(na, -v3_dot(na, ca), ca, na), v3_normalize(na), v3_cross(ca, na, ba);
    v3_normalize(cb), v3_axpy(nb, -v3_dot(nb, cb), cb, nb), v3_normalize(nb), v3_cross(cb, nb, bb);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) R[i][k] = cb[i] * ca[k] + nb[i] * na[k] + bb[i] * ba[k];
    /* quaternion (Shepperd), then the rotation vector 2 atan2(|v|, w) v / |v| */
    double tr = R[0][0] + R[1][1] + R[2][2], q[4];
    if (tr > 0) {
        double s = 2 * sqrt(1 + tr);
        q[0] = s / 4, q[1] = (R[2][1] - R[1][2]) / s, q[2] = (R[0][2] - R[2][0]) / s, q[3] = (R[1][0] - R[0][1]) / s;
    } else if (R[0][0] > R[1][1] && R[0][0] > R[2][2]) {
        double s = 2 * sqrt(1 + R[0][0] - R[1][1] - R[2][2]);
        q[0] = (R[2][1] - R[1][2]) / s, q[1] = s / 4, q[2] = (R[0][1] + R[1][0]) / s, q[3] = (R[0][2] + R[2][0]) / s;
    } else if (R[1][1] > R[2][2]) {
        double s = 2 * sqrt(1 + R[1][1] - R[0][0] - R[2][2]);
        q[0] = (R[0][2] - R[2][0]) / s, q[1] = (R[0][1] + R[1][0]) / s, q[2] = s / 4, q[3] = (R[1][2] + R[2][1]) / s;
    } else {
        double s = 2 * sqrt(1 + R[2][2] - R[0][0] - R[1][1]);
        q[0] = (R[1][0] - R[0][1]) / s, q[1] = (R[0][2] + R[2][0]) / s, q[2] = (R[1][2] + R[2][1]) / s, q[3] = s / 4;
    }
    if (q[0] < 0) q[0] = -q[0], q[1] = -q[1], q[2] = -q[2], q[3] = -q[3];
    double vn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double f = vn > 1e-300 ? 2 * atan2(vn, q[0]) / vn : 2.0;
    v3_set(w, f * q[1], f * q[2], f * q[3]);
}

/* Free edges of a segment: [first, last] (joint edges excluded); first index of its θ in q. */
static void lo_free_edges(const cs_linkage *lk, int64_t s, int64_t *first, int64_t *last, int64_t *theta0)
{
    cs_linkage_segment_info info;
    cs_linkage_segment(lk, s, &info);
    const cs_rod *rod = cs_linkage_segment_rod(lk, s);
    int64_t ne = cs_rod_nedges(rod), ends = (info.joint_start >= 0) + (info.joint_end >= 0);
    int64_t nvfree = cs_rod_nvertices(rod) - 2 * ends;
    *first = info.joint_start >= 0 ? 1 : 0;
    *last = info.joint_end >= 0 ? ne - 2 : ne - 1;
    *theta0 = info.var_offset + 3 * nvfree;
}

/* ---------------------------------------------------------------------------------- */
/* State restore */

static cs_status lo_restore(const cs_linkage_file *f, cs_linkage *lk, cs_error *err)
{
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk);
    const double *qs = f->state_q;
    double *q = cs_malloc(sizeof(double) * (size_t)n), *qn = cs_malloc(sizeof(double) * (size_t)n);
    char *kind = cs_calloc((size_t)n, 1); /* 0 interpolated, 1 ω, 2 free θ */
    if (!q || !qn || !kind) {
        cs_free(q), cs_free(qn), cs_free(kind);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 3; ++c) kind[cs_linkage_joint_var(lk, j) + CS_LINKAGE_OMEGA + c] = 1;
    for (int64_t s = 0; s < ns; ++s) {
        int64_t a, b, t0;
        lo_free_edges(lk, s, &a, &b, &t0);
        for (int64_t e = a; e <= b; ++e) kind[t0 + e - a] = 2;
    }
    cs_status st = CS_OK;
    const int M = CS_LINKAGE_RESTORE_STEPS;
    for (int i = 1; i <= M && st == CS_OK; ++i) {
        double r = 1.0 / (double)(M - i + 1);
        for (int64_t k = 0; k < n; ++k)
            qn[k] = kind[k] == 0 ? (i == M ? qs[k] : q[k] + r * (qs[k] - q[k])) : kind[k] == 1 ? 0.0 : q[k];
        for (int64_t j = 0; j < nj; ++j) {
            double cur[6], w[3];
            lo_joint_frame(lk, q, j, cur);
            lo_frame_rotation(cur, f->state_frames + 6 * j, w);
            for (int c = 0; c < 3; ++c) qn[cs_linkage_joint_var(lk, j) + CS_LINKAGE_OMEGA + c] = r * w[c];
        }
        st = cs_linkage_set_state(lk, qn, err);
        memcpy(q, qn, sizeof(double) * (size_t)n);
    }
    /* material angles: d1 as saved, each vertex twist on its branch in (-π, π] */
    for (int64_t s = 0, off = 0; s < ns && st == CS_OK; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        int64_t nx = cs_rod_nvars(rod), ne = cs_rod_nedges(rod), a, b, t0;
        lo_free_edges(lk, s, &a, &b, &t0);
        double *x = cs_malloc(sizeof(double) * (size_t)nx);
        if (!x) {
            st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
            break;
        }
        memcpy(x, cs_linkage_segment_state(lk, s), sizeof(double) * (size_t)nx);
        for (int64_t e = a; e <= b; ++e) {
            double t[3], d1[3], d2[3], kappa[2], tw = 0;
            const double *want = f->state_d1 + 3 * (off + e);
            cs_rod_material_frame(rod, x, e, t, d1, d2);
            int64_t it = cs_rod_theta_index(rod, e);
            x[it] += atan2(v3_dot(want, d2), v3_dot(want, d1));
            if (e >= 1) {
                cs_rod_vertex_strain(rod, x, e, kappa, &tw);
                while (tw > CS_PI) x[it] -= 2 * CS_PI, tw -= 2 * CS_PI;
                while (tw <= -CS_PI) x[it] += 2 * CS_PI, tw += 2 * CS_PI;
            }
            q[t0 + e - a] = x[it];
        }
        cs_free(x);
        off += ne;
    }
    if (st == CS_OK) st = cs_linkage_set_state(lk, q, err);
    if (st == CS_OK) {
        double E = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
        /* relative, down to round-off: a state that rests stress-free has an energy of 1e-25 J or so,
         * whose digits are noise; 1e-16 Y V0 is the energy of strains of about 1e-8 */
        double tol = 1e-8 * fabs(f->state_energy) + 1e-16 * cs_linkage_stiffness_volume(lk);
        if (!(fabs(E - f->state_energy) <= tol))
            st = cs_error_set(err, CS_ERR_INVALID, "state: the restored state has energy %.17g J, but the file "
                              "says %.17g J (the state does not belong to this linkage)", E, f->state_energy);
    }
    cs_free(q), cs_free(qn), cs_free(kind);
    return st;
}

/* The rest-length solve of a straight-rest file without rest lengths (linkage_format.h). */
static cs_status lo_rest_length_solve(const cs_linkage_file *f, cs_linkage *lk, cs_rest_length_report *rep,
                                      cs_error *err)
{
    if (f->rest != CS_LINKAGE_REST_STRAIGHT || !f->rest_solve || f->rest_lengths || f->has_state) return CS_OK;
    cs_error e2;
    cs_status st = cs_linkage_rest_length_solve(lk, NULL, rep, &e2);
    if (st != CS_OK) cs_error_set(err, st, "rest lengths of the assembled state: %s", e2.message);
    return st;
}

cs_linkage *cs_linkage_file_create_report(const cs_linkage_file *f, cs_rest_length_report *rep, cs_error *err)
{
    if (rep) memset(rep, 0, sizeof *rep);
    if (!f) {
        cs_error_set(err, CS_ERR_INVALID, "linkage file is NULL");
        return NULL;
    }
    cs_linkage *lk = cs_linkage_create(&f->def, err);
    /* attraction to the flat joints of the file, set before a saved state is restored */
    if (lk && cs_linkage_set_attraction(lk, f->attraction, NULL, err) != CS_OK) cs_linkage_destroy(&lk);
    /* the cables too: their default rest lengths are the flat spans, and a saved energy holds theirs */
    if (lk && f->ncables > 0 && cs_linkage_set_cables(lk, f->ncables, f->cables, err) != CS_OK) cs_linkage_destroy(&lk);
    if (lk && f->has_state && lo_restore(f, lk, err) != CS_OK) cs_linkage_destroy(&lk);
    if (lk && lo_rest_length_solve(f, lk, rep, err) != CS_OK) cs_linkage_destroy(&lk);
    return lk;
}

cs_linkage *cs_linkage_file_create(const cs_linkage_file *f, cs_error *err)
{
    return cs_linkage_file_create_report(f, NULL, err);
}

/* ---------------------------------------------------------------------------------- */
/* Writing */

static json_t *lo_vec(const double *v, int n)
{
    json_t *a = json_array();
    for (int k = 0; a && k < n; ++k) json_array_append_new(a, json_real(v[k]));
    return a;
}

static json_t *lo_rod_json(const cs_linkage_file *f, const csi_lf_rod *rod)
{
    json_t *o = json_object(), *js = json_array();
    for (int64_t k = 0; k < rod->njoints; ++k) json_array_append_new(js, json_integer(rod->joints[k]));
    json_object_set_new(o, "joints", js);
    if (rod->closed) json_object_set_new(o, "closed", json_true());
    if (rod->has_start) json_object_set_new(o, "start", lo_vec(rod->start, 3));
    if (rod->has_end) json_object_set_new(o, "end", lo_vec(rod->end, 3));
    bool curved = false;
    for (int64_t k = 0; k < rod->nseg; ++k) curved |= rod->seg_points[k] != NULL;
    if (curved) {
        json_t *segs = json_array();
        for (int64_t k = 0; k < rod->nseg; ++k) {
            json_t *pts = json_array();
            if (rod->seg_points[k]) {
                for (int64_t i = 0; i < rod->seg_npoints[k]; ++i)
                    json_array_append_new(pts, lo_vec(rod->seg_points[k] + 3 * i, 3));
            } else { /* straight: its two end points */
                json_array_append_new(pts, lo_vec(csi_lf_seg_end(f, rod, k, 0), 3));
                json_array_append_new(pts, lo_vec(csi_lf_seg_end(f, rod, k, 1), 3));
            }
            json_array_append_new(segs, json_pack("{s:o}", "points", pts));
        }
        json_object_set_new(o, "segments", segs);
    }
    if (rod->material >= 0) json_object_set_new(o, "material", json_string(f->materials[rod->material].name));
    if (rod->section >= 0) json_object_set_new(o, "section", json_string(f->sections[rod->section].name));
    return o;
}

static json_t *lo_state_json(const cs_linkage_file *f, cs_linkage *lk)
{
    (void)f;
    const double *q = cs_linkage_state(lk);
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk);
    json_t *st = json_object(), *jq = json_array(), *jf = json_array(), *jd = json_array();
    json_object_set_new(st, "average_angle_deg", json_real(q[cs_linkage_average_angle_index(lk)] * 180 / CS_PI));
    json_object_set_new(st, "energy", json_real(cs_linkage_energy(lk, q, NULL)));
    for (int64_t k = 0; k < n; ++k) json_array_append_new(jq, json_real(q[k]));
    for (int64_t j = 0; j < nj; ++j) {
        double fr[6];
        lo_joint_frame(lk, q, j, fr);
        json_array_append_new(jf, lo_vec(fr, 6));
    }
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        const double *x = cs_linkage_segment_state(lk, s);
        json_t *seg = json_array();
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) {
            double t[3], d1[3], d2[3];
            cs_rod_material_frame(rod, x, e, t, d1, d2);
            json_array_append_new(seg, lo_vec(d1, 3));
        }
        json_array_append_new(jd, seg);
    }
    json_object_set_new(st, "q", jq);
    json_object_set_new(st, "joint_frames", jf);
    json_object_set_new(st, "material_d1", jd);
    return st;
}

/* Rest state (with the linkage's segment rest lengths, so that a reload is exact) and stacking. */
static void lo_model_json(const cs_linkage_file *f, const cs_linkage *lk, json_t *root)
{
    if (f->rest == CS_LINKAGE_REST_STRAIGHT) {
        int64_t ns = cs_linkage_nsegments(lk);
        double *L = cs_malloc(sizeof(double) * (size_t)(ns > 0 ? ns : 1));
        json_object_set_new(root, "rest", json_string("straight"));
        if (L && cs_linkage_segment_rest_lengths(lk, L, NULL) == CS_OK) {
            json_t *a = json_array();
            for (int64_t k = 0; k < ns; ++k) json_array_append_new(a, json_real(L[k]));
            json_object_set_new(root, "rest_lengths", a);
        }
        cs_free(L);
    }
    if (f->stacking == CS_LINKAGE_STACK_NONE) json_object_set_new(root, "stacking", json_string("none"));
    if (f->stacking == CS_LINKAGE_STACK_OFFSETS) {
        json_t *a = json_array();
        for (int64_t j = 0; j < f->njoints; ++j) json_array_append_new(a, lo_vec(f->offsets + 2 * j, 2));
        json_object_set_new(root, "stacking", a);
    }
}

char *cs_linkage_file_json(const cs_linkage_file *f, cs_linkage *lk, const cs_linkage_deployment *dep,
                           cs_error *err)
{
    csi_json_use_allocator();
    if (!f || !lk) {
        cs_error_set(err, CS_ERR_INVALID, "linkage output: file or linkage is NULL");
        return NULL;
    }
    if (!cs_all_finite(cs_linkage_state(lk), (size_t)cs_linkage_nvars(lk))) {
        cs_error_set(err, CS_ERR_INVALID, "linkage output: the state contains NaN or Inf");
        return NULL;
    }
    const cs_linkage_deployment *d = dep ? dep : &f->deployment;
    uint64_t failures = cs_alloc_stats_get().failures;
    json_t *root = json_object();
    json_object_set_new(root, "format", json_string(CS_LINKAGE_FORMAT));
    if (f->name) json_object_set_new(root, "name", json_string(f->name));
    if (f->description) json_object_set_new(root, "description", json_string(f->description));
    json_object_set(root, "materials", f->materials_json);
    json_object_set(root, "sections", f->sections_json);
    json_object_set_new(root, "material", json_string(f->materials[f->default_material].name));
    json_object_set_new(root, "section", json_string(f->sections[f->default_section].name));
    json_object_set_new(root, "edges_per_segment", json_integer(f->edges_per_segment));
    json_t *joints = json_array();
    for (int64_t j = 0; j < f->njoints; ++j)
        json_array_append_new(joints, f->has_normal[j] ? json_pack("{s:o,s:o}", "position",
                                                                   lo_vec(f->positions + 3 * j, 3), "normal",
                                                                   lo_vec(f->normals + 3 * j, 3))
                                                       : lo_vec(f->positions + 3 * j, 3));
    json_object_set_new(root, "joints", joints);
    json_t *rods = json_array();
    for (int64_t i = 0; i < f->nrods; ++i) json_array_append_new(rods, lo_rod_json(f, &f->rods[i]));
    json_object_set_new(root, "rods", rods);
    if (f->nactuated > 0) {
        json_t *a = json_array();
        for (int64_t k = 0; k < f->nactuated; ++k) json_array_append_new(a, json_integer(f->actuated[k]));
        json_object_set_new(root, "actuation", json_pack("{s:o}", "joints", a));
    }
    if (f->pin_joint >= 0) json_object_set_new(root, "pin_joint", json_integer(f->pin_joint));
    if (f->attraction > 0) json_object_set_new(root, "attraction", json_real(f->attraction));
    json_t *dj = json_object();
    if (!isnan(d->angle)) json_object_set_new(dj, "angle_deg", json_real(d->angle * 180 / CS_PI));
    else if (!isnan(d->delta)) json_object_set_new(dj, "delta_deg", json_real(d->delta * 180 / CS_PI));
    json_object_set_new(dj, "steps", json_integer(d->steps));
    json_object_set_new(dj, "perturbation", json_real(d->perturbation));
    /* the file's own cable deployment (a deployed state's cables are already shortened) */
    if (!dep && f->shortening > 0) json_object_set_new(dj, "shortening", json_real(f->shortening));
    json_object_set_new(root, "deployment", dj);
    lo_model_json(f, lk, root);
    json_t *cables = csi_cables_json(lk); /* their current rest lengths: the saved energy's */
    if (cables) json_object_set_new(root, "cables", cables);
    json_object_set_new(root, "state", lo_state_json(f, lk));
    return csi_json_dump(root, JSON_INDENT(1) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17), failures,
                         "linkage output", err);
}

cs_status cs_linkage_file_write(const cs_linkage_file *f, cs_linkage *lk, const cs_linkage_deployment *dep,
                                const char *path, cs_error *err)
{
    char *text = cs_linkage_file_json(f, lk, dep, err);
    if (!text) return err ? err->status : CS_ERR_NOMEM;
    size_t n = strlen(text);
    text[n] = '\n'; /* replace the terminator: write n + 1 bytes ending in a newline */
    cs_status st = cs_write_file_atomic(path, text, n + 1, err);
    cs_free(text);
    return st;
}
