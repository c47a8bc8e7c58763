/* Reading of "cshell.linkage/1" files and OBJ line graphs into a linkage definition, and
 * building the linkage with its saved state (design notes in include/cshell/linkage_format.h).
 * Writing and state capture: linkage_output.c. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/linkage_format.h"
#include "cshell/linkage_obj.h"
#include "cshell/section_json.h"
#include "geom/graph.h"
#include "io/cables_format.h"
#include "io/linkage_format_internal.h"
#include "io/material_section.h"

/* ---------------------------------------------------------------------------------- */
/* Lifetime */

void cs_linkage_file_destroy(cs_linkage_file **fp)
{
    if (!fp || !*fp) return;
    cs_linkage_file *f = *fp;
    for (int64_t i = 0; i < f->nmaterials; ++i) cs_free(f->materials[i].name);
    for (int64_t i = 0; i < f->nsections; ++i) {
        cs_free(f->sections[i].name);
        cs_section_destroy(&f->sections[i].section);
    }
    for (int64_t i = 0; i < f->nrods; ++i) {
        csi_lf_rod *r = &f->rods[i];
        for (int64_t k = 0; k < r->nseg; ++k) cs_free(r->seg_points ? r->seg_points[k] : NULL);
        cs_free(r->joints), cs_free(r->seg_points), cs_free(r->seg_npoints);
    }
    if (f->materials_json) json_decref(f->materials_json);
    if (f->sections_json) json_decref(f->sections_json);
    cs_free(f->materials), cs_free(f->sections), cs_free(f->rods);
    cs_free(f->positions), cs_free(f->normals), cs_free(f->has_normal), cs_free(f->actuated);
    cs_free(f->segdefs), cs_free(f->stress), cs_free(f->seg_rod), cs_free(f->yield);
    cs_free(f->state_q), cs_free(f->state_frames), cs_free(f->state_d1);
    cs_free(f->rest_lengths), cs_free(f->offsets), cs_free(f->cables);
    cs_free(f->name), cs_free(f->description);
    cs_free(f);
    *fp = NULL;
}

const cs_linkage_def *cs_linkage_file_def(const cs_linkage_file *f) { return &f->def; }
const cs_stress_material *cs_linkage_file_stress(const cs_linkage_file *f) { return f->stress; }
const double *cs_linkage_file_yield_stress(const cs_linkage_file *f) { return f->yield; }
const char *cs_linkage_file_name(const cs_linkage_file *f) { return f->name; }

double cs_linkage_file_default_yield_stress(const cs_linkage_file *f)
{
    double y = f->materials[f->default_material].yield_stress;
    return y > 0 ? y : NAN;
}

const cs_section *cs_linkage_file_section(const cs_linkage_file *f)
{
    return f->sections[f->default_section].section;
}
cs_linkage_deployment cs_linkage_file_deployment(const cs_linkage_file *f) { return f->deployment; }

double cs_linkage_file_shortening(const cs_linkage_file *f) { return f->shortening; }

const cs_linkage_cable_def *cs_linkage_file_cables(const cs_linkage_file *f, int64_t *n)
{
    *n = f->ncables;
    return f->cables;
}

double cs_linkage_file_perturbation(const cs_linkage_file *f, int direction)
{
    double p = f->deployment.perturbation;
    if (direction == 0) return p;
    if (p == 0) {
        const cs_linkage_def *d = cs_linkage_file_def(f);
        p = CS_SIDE_BUMP * cs_xy_bounds(d->njoints, d->joint_positions, 3, NULL, NULL);
    }
    return direction > 0 ? fabs(p) : -fabs(p);
}
bool cs_linkage_file_has_state(const cs_linkage_file *f) { return f->has_state; }

static cs_linkage_file *lf_new(void)
{
    cs_linkage_file *f = cs_calloc(1, sizeof *f);
    if (!f) return NULL;
    f->edges_per_segment = 10;
    f->pin_joint = -1;
    f->deployment = (cs_linkage_deployment){NAN, NAN, 40, 0.0};
    f->rest = CS_LINKAGE_REST_FLAT;
    f->rest_solve = true;
    f->stacking = CS_LINKAGE_STACK_SECTIONS;
    return f;
}

/* ---------------------------------------------------------------------------------- */
/* Materials, sections, defaults */

static cs_status lf_read_library(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    cs_status st = csi_scn_read_named(r, root, "materials", sizeof *f->materials, csi_scn_read_material,
                                     (void **)&f->materials, &f->nmaterials);
    if (st == CS_OK)
        st = csi_scn_read_named(r, root, "sections", sizeof *f->sections, csi_scn_read_section,
                               (void **)&f->sections, &f->nsections);
    if (st != CS_OK) return st;
    f->materials_json = json_deep_copy(json_object_get(root, "materials"));
    f->sections_json = json_deep_copy(json_object_get(root, "sections"));
    if (!f->materials_json || !f->sections_json) return csi_scn_nomem(r);
    return CS_OK;
}

/* obj[key] names a material or a section; *out its index (untouched when absent and optional). */
static cs_status lf_read_ref(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                                const cs_linkage_file *f, bool section, int64_t *out)
{
    const json_t *v = json_object_get(obj, key);
    if (!v) return required ? csi_json_fail_key(r, key, CS_ERR_PARSE, "required field is missing") : CS_OK;
    size_t mark = csi_json_push_key(r, key);
    cs_status st = section ? csi_scn_read_ref(r, v, f->sections, sizeof *f->sections, f->nsections, "section", out)
                           : csi_scn_read_ref(r, v, f->materials, sizeof *f->materials, f->nmaterials, "material",
                                             out);
    csi_json_pop(r, mark);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Joints */

static cs_status lf_read_joint(csi_json_reader *r, const json_t *v, cs_linkage_file *f, int64_t j)
{
    double *p = f->positions + 3 * j;
    if (json_is_array(v)) return csi_json_as_vector(r, v, 3, p);
    if (!json_is_object(v))
        return csi_json_fail(r, CS_ERR_PARSE, "expected [x, y, z] or {\"position\": [..], \"normal\": [..]}, got %s",
                          csi_json_type_name(v));
    static const char *const keys[] = {"position", "normal", NULL};
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_vector(r, v, "position", true, 3, p);
    if (st == CS_OK && json_object_get(v, "normal")) {
        double *n = f->normals + 3 * j;
        st = csi_json_vector(r, v, "normal", true, 3, n);
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (st == CS_OK && !(len > 0)) st = csi_json_fail_key(r, "normal", CS_ERR_INVALID, "must not be zero");
        f->has_normal[j] = true;
    }
    return st;
}

static cs_status lf_read_joints(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "joints", true, &arr);
    if (st != CS_OK) return st;
    size_t n = json_array_size(arr);
    if (n == 0) return csi_json_fail_key(r, "joints", CS_ERR_INVALID, "must contain at least one joint");
    f->njoints = (int64_t)n;
    f->positions = cs_calloc(3 * n, sizeof(double));
    f->normals = cs_calloc(3 * n, sizeof(double));
    f->has_normal = cs_calloc(n, sizeof(bool));
    if (!f->positions || !f->normals || !f->has_normal) return csi_scn_nomem(r);
    for (size_t j = 0; j < n; ++j) f->normals[3 * j + 2] = 1.0;
    size_t mark = csi_json_push_key(r, "joints");
    for (size_t j = 0; j < n && st == CS_OK; ++j) {
        size_t inner = csi_json_push_index(r, j);
        st = lf_read_joint(r, json_array_get(arr, j), f, (int64_t)j);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Rods */

static double lf_dist(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Start (which = 0) or end point (1) of segment k of rod r: a joint's position or a free end. */
const double *csi_lf_seg_end(const cs_linkage_file *f, const csi_lf_rod *r, int64_t k, int which)
{
    int64_t idx = k - (r->has_start ? 1 : 0) + which; /* index into r->joints */
    if (idx < 0) return r->start;
    if (idx >= r->njoints) return r->closed ? f->positions + 3 * r->joints[0] : r->end;
    return f->positions + 3 * r->joints[idx];
}

static cs_status lf_read_rod_joints(csi_json_reader *r, const json_t *v, const cs_linkage_file *f, csi_lf_rod *rod)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, v, "joints", true, &arr);
    if (st != CS_OK) return st;
    size_t n = json_array_size(arr);
    if (n == 0) return csi_json_fail_key(r, "joints", CS_ERR_INVALID, "a rod must pass through at least one joint");
    rod->njoints = (int64_t)n;
    rod->joints = cs_malloc(sizeof(int64_t) * n);
    if (!rod->joints) return csi_scn_nomem(r);
    size_t mark = csi_json_push_key(r, "joints");
    for (size_t k = 0; k < n && st == CS_OK; ++k) {
        size_t inner = csi_json_push_index(r, k);
        const json_t *e = json_array_get(arr, k);
        if (!json_is_integer(e)) {
            st = csi_json_fail(r, CS_ERR_PARSE, "expected a joint index (an integer), got %s", csi_json_type_name(e));
        } else {
            json_int_t j = json_integer_value(e);
            if (j < 0 || j >= f->njoints)
                st = csi_json_fail(r, CS_ERR_INVALID, "joint %" JSON_INTEGER_FORMAT " does not exist (joints 0 to %" PRId64 ")",
                                j, f->njoints - 1);
            for (size_t m = 0; m < k && st == CS_OK; ++m)
                if (rod->joints[m] == j)
                    st = csi_json_fail(r, CS_ERR_INVALID, "the rod passes joint %" JSON_INTEGER_FORMAT " twice", j);
            rod->joints[k] = (int64_t)j;
        }
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* Zero-length segments (consecutive joints or free points at the same place). */
static cs_status lf_check_lengths(csi_json_reader *r, const cs_linkage_file *f, csi_lf_rod *rod)
{
    for (int64_t k = 0; k < rod->nseg; ++k) {
        const double *a = csi_lf_seg_end(f, rod, k, 0), *b = csi_lf_seg_end(f, rod, k, 1);
        if (lf_dist(a, b) > 1e-12 * (1 + fmax(fabs(a[0]) + fabs(a[1]) + fabs(a[2]), 0))) continue;
        int64_t idx = k - (rod->has_start ? 1 : 0) + 1;
        if (idx >= rod->njoints && rod->closed)
            return csi_json_fail_key(r, "joints", CS_ERR_INVALID, "zero-length segment: the closed rod's last joint %" PRId64
                                     " is at the place of its first joint %" PRId64, rod->joints[idx - 1], rod->joints[0]);
        if (idx >= rod->njoints) return csi_json_fail_key(r, "end", CS_ERR_INVALID, "zero-length segment: the end point is on the last joint");
        if (idx == 0) return csi_json_fail_key(r, "start", CS_ERR_INVALID, "zero-length segment: the start point is on the first joint");
        size_t mark = csi_json_push_key(r, "joints");
        csi_json_push_index(r, (size_t)idx);
        cs_status st = csi_json_fail(r, CS_ERR_INVALID, "zero-length segment: joints %" PRId64 " and %" PRId64
                                  " are at the same place", rod->joints[idx - 1], rod->joints[idx]);
        csi_json_pop(r, mark);
        return st;
    }
    return CS_OK;
}

static cs_status lf_read_segments(csi_json_reader *r, const json_t *v, const cs_linkage_file *f, csi_lf_rod *rod)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, v, "segments", false, &arr);
    if (st != CS_OK || !arr) return st;
    if ((int64_t)json_array_size(arr) != rod->nseg)
        return csi_json_fail_key(r, "segments", CS_ERR_INVALID,
                              "has %zu entries, but the rod has %" PRId64 " segments (between its joints, plus "
                              "%s)", json_array_size(arr), rod->nseg,
                              rod->closed ? "the closing one from its last joint to its first" : "one per free end");
    size_t mark = csi_json_push_key(r, "segments");
    static const char *const keys[] = {"points", NULL};
    for (int64_t k = 0; k < rod->nseg && st == CS_OK; ++k) {
        size_t inner = csi_json_push_index(r, (size_t)k);
        const json_t *s = json_array_get(arr, (size_t)k);
        const json_t *pts = NULL;
        st = csi_json_check_object(r, s, keys);
        if (st == CS_OK) st = csi_json_array(r, s, "points", true, &pts);
        size_t pm = csi_json_push_key(r, "points");
        if (st == CS_OK) st = csi_json_as_points(r, pts, 3, 2, &rod->seg_points[k], &rod->seg_npoints[k]);
        if (st == CS_OK) {
            const double *p = rod->seg_points[k];
            int64_t m = rod->seg_npoints[k];
            double len = 0;
            for (int64_t i = 0; i + 1 < m; ++i) {
                double l = lf_dist(p + 3 * i, p + 3 * i + 3);
                if (!(l > 0)) {
                    st = csi_json_fail(r, CS_ERR_INVALID, "zero-length segment piece between points %" PRId64 " and %" PRId64,
                                    i, i + 1);
                    break;
                }
                len += l;
            }
            const double *a = csi_lf_seg_end(f, rod, k, 0), *b = csi_lf_seg_end(f, rod, k, 1);
            if (st == CS_OK && (lf_dist(p, a) > 1e-6 * len || lf_dist(p + 3 * (m - 1), b) > 1e-6 * len))
                st = csi_json_fail(r, CS_ERR_INVALID, "the polyline must start and end at the segment's end points "
                                "(joint positions or free points), to 1e-6 of its length");
        }
        csi_json_pop(r, pm);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

static cs_status lf_read_rod(csi_json_reader *r, const json_t *v, cs_linkage_file *f, csi_lf_rod *rod)
{
    static const char *const keys[] = {"joints", "closed", "start", "end", "segments", "material", "section", NULL};
    rod->material = rod->section = -1;
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_bool(r, v, "closed", false, &rod->closed);
    if (st == CS_OK) st = lf_read_rod_joints(r, v, f, rod);
    if (st == CS_OK && rod->closed && (json_object_get(v, "start") || json_object_get(v, "end")))
        return csi_json_fail_key(r, json_object_get(v, "start") ? "start" : "end", CS_ERR_INVALID,
                                 "a closed rod has no free end");
    if (st == CS_OK && rod->closed && rod->njoints < 2)
        return csi_json_fail_key(r, "joints", CS_ERR_INVALID,
                                 "a closed rod must pass through at least two joints (it closes from its last "
                                 "joint back to its first)");
    if (st == CS_OK && json_object_get(v, "start")) {
        rod->has_start = true;
        st = csi_json_vector(r, v, "start", true, 3, rod->start);
    }
    if (st == CS_OK && json_object_get(v, "end")) {
        rod->has_end = true;
        st = csi_json_vector(r, v, "end", true, 3, rod->end);
    }
    if (st != CS_OK) return st;
    rod->nseg = rod->closed ? rod->njoints : rod->njoints - 1 + rod->has_start + rod->has_end;
    if (rod->nseg < 1)
        return csi_json_fail_key(r, "joints", CS_ERR_INVALID,
                              "a rod with one joint needs a free 'start' or 'end' point (it has no segment)");
    rod->seg_points = cs_calloc((size_t)rod->nseg, sizeof(double *));
    rod->seg_npoints = cs_calloc((size_t)rod->nseg, sizeof(int64_t));
    if (!rod->seg_points || !rod->seg_npoints) return csi_scn_nomem(r);
    st = lf_check_lengths(r, f, rod);
    if (st == CS_OK) st = lf_read_segments(r, v, f, rod);
    if (st == CS_OK) st = lf_read_ref(r, v, "material", false, f, false, &rod->material);
    if (st == CS_OK) st = lf_read_ref(r, v, "section", false, f, true, &rod->section);
    return st;
}

static cs_status lf_read_rods(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "rods", true, &arr);
    if (st != CS_OK) return st;
    size_t n = json_array_size(arr);
    if (n == 0) return csi_json_fail_key(r, "rods", CS_ERR_INVALID, "must contain at least one rod");
    f->rods = cs_calloc(n, sizeof *f->rods);
    if (!f->rods) return csi_scn_nomem(r);
    size_t mark = csi_json_push_key(r, "rods");
    for (size_t i = 0; i < n && st == CS_OK; ++i) {
        size_t inner = csi_json_push_index(r, i);
        f->nrods = (int64_t)i + 1;
        st = lf_read_rod(r, json_array_get(arr, i), f, &f->rods[i]);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* Every joint on exactly two rods; the rod graph two-coloured (bipartite). */
static cs_status lf_check_topology(csi_json_reader *r, const cs_linkage_file *f)
{
    int64_t nj = f->njoints, nr = f->nrods;
    int64_t *on = cs_malloc(sizeof(int64_t) * 2 * (size_t)nj);
    int *colour = cs_malloc(sizeof(int) * (size_t)nr);
    int64_t *len = cs_malloc(sizeof(int64_t) * (size_t)nr);
    const int64_t **seq = cs_malloc(sizeof(int64_t *) * (size_t)nr);
    if (!on || !colour || !len || !seq) {
        cs_free(on), cs_free(colour), cs_free(len), cs_free(seq);
        return csi_scn_nomem(r);
    }
    cs_status st = CS_OK;
    for (int64_t j = 0; j < 2 * nj; ++j) on[j] = -1;
    for (int64_t i = 0; i < nr && st == CS_OK; ++i)
        for (int64_t k = 0; k < f->rods[i].njoints && st == CS_OK; ++k) {
            int64_t j = f->rods[i].joints[k];
            if (on[2 * j] < 0) on[2 * j] = i;
            else if (on[2 * j + 1] < 0) on[2 * j + 1] = i;
            else {
                char path[64];
                snprintf(path, sizeof path, "rods[%" PRId64 "].joints[%" PRId64 "]", i, k);
                size_t mark = csi_json_push_key(r, path);
                st = csi_json_fail(r, CS_ERR_INVALID, "joint %" PRId64 " is already on rods %" PRId64 " and %" PRId64
                                ": a joint joins exactly two rods", j, on[2 * j], on[2 * j + 1]);
                csi_json_pop(r, mark);
            }
        }
    for (int64_t j = 0; j < nj && st == CS_OK; ++j)
        if (on[2 * j + 1] < 0) {
            size_t mark = csi_json_push_key(r, "joints");
            csi_json_push_index(r, (size_t)j);
            st = csi_json_fail(r, CS_ERR_INVALID, "the joint is on %s rod: a joint joins exactly two rods",
                            on[2 * j] < 0 ? "no" : "only one");
            csi_json_pop(r, mark);
        }
    for (int64_t i = 0; i < nr; ++i) len[i] = f->rods[i].njoints, seq[i] = f->rods[i].joints;
    csi_graph_conflict c;
    cs_status cst = st == CS_OK ? csi_graph_two_colour_sequences(nr, len, seq, on, colour, &c) : CS_OK;
    if (cst == CS_ERR_NOMEM) {
        st = csi_scn_nomem(r);
    } else if (cst != CS_OK) {
        size_t mark = csi_json_push_key(r, "rods");
        csi_json_push_index(r, (size_t)c.v);
        st = csi_json_fail(r, CS_ERR_INVALID, "the rods are not bipartite: rods %" PRId64 " and %" PRId64
                           " cross at joint %" PRId64 " but an odd cycle of crossings puts them in the "
                           "same family", c.u, c.v, c.label);
        csi_json_pop(r, mark);
    }
    cs_free(on), cs_free(colour), cs_free(len), cs_free(seq);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Actuation, pin, deployment, state */

static cs_status lf_read_joint_index(csi_json_reader *r, const json_t *e, const cs_linkage_file *f, int64_t *out)
{
    if (!json_is_integer(e))
        return csi_json_fail(r, CS_ERR_PARSE, "expected a joint index (an integer), got %s", csi_json_type_name(e));
    json_int_t j = json_integer_value(e);
    if (j < 0 || j >= f->njoints)
        return csi_json_fail(r, CS_ERR_INVALID, "joint %" JSON_INTEGER_FORMAT " does not exist (joints 0 to %" PRId64 ")", j,
                          f->njoints - 1);
    *out = (int64_t)j;
    return CS_OK;
}

static cs_status lf_read_actuation(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const json_t *v = NULL, *arr = NULL;
    cs_status st = csi_json_object(r, root, "actuation", false, &v);
    if (st != CS_OK || !v) return st;
    static const char *const keys[] = {"joints", NULL};
    size_t mark = csi_json_push_key(r, "actuation");
    st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_array(r, v, "joints", true, &arr);
    size_t n = arr ? json_array_size(arr) : 0;
    if (st == CS_OK && n < 1) st = csi_json_fail_key(r, "joints", CS_ERR_INVALID, "must name at least one joint");
    if (st == CS_OK) {
        f->actuated = cs_malloc(sizeof(int64_t) * n);
        if (!f->actuated) st = csi_scn_nomem(r);
    }
    size_t inner0 = csi_json_push_key(r, "joints");
    for (size_t k = 0; k < n && st == CS_OK; ++k) {
        size_t inner = csi_json_push_index(r, k);
        st = lf_read_joint_index(r, json_array_get(arr, k), f, &f->actuated[k]);
        for (size_t m = 0; m < k && st == CS_OK; ++m)
            if (f->actuated[m] == f->actuated[k])
                st = csi_json_fail(r, CS_ERR_INVALID, "joint %" PRId64 " is listed twice", f->actuated[k]);
        f->nactuated = (int64_t)k + 1;
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, inner0);
    csi_json_pop(r, mark);
    return st;
}

static cs_status lf_angle(csi_json_reader *r, const json_t *v, const char *key, bool open_interval, double *out)
{
    if (!json_object_get(v, key)) return CS_OK;
    double deg = 0;
    cs_status st = csi_json_number(r, v, key, true, &deg);
    if (st == CS_OK && open_interval && !(deg > 0 && deg < 180))
        return csi_json_fail_key(r, key, CS_ERR_INVALID, "%g is outside (0, 180) degrees", deg);
    if (st == CS_OK && !open_interval && !(deg > -180 && deg < 180 && deg != 0))
        return csi_json_fail_key(r, key, CS_ERR_INVALID, "%g is not a non-zero angle in (-180, 180) degrees", deg);
    *out = deg * CS_DEG;
    return st;
}

static cs_status lf_read_deployment(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const json_t *v = NULL;
    cs_status st = csi_json_object(r, root, "deployment", false, &v);
    if (st != CS_OK || !v) return st;
    static const char *const keys[] = {"angle_deg", "delta_deg", "steps", "perturbation", "shortening", NULL};
    size_t mark = csi_json_push_key(r, "deployment");
    int64_t steps = f->deployment.steps;
    st = csi_json_check_object(r, v, keys);
    if (st == CS_OK && json_object_get(v, "angle_deg") && json_object_get(v, "delta_deg"))
        st = csi_json_fail(r, CS_ERR_PARSE, "give at most one of 'angle_deg' and 'delta_deg'");
    if (st == CS_OK) st = lf_angle(r, v, "angle_deg", true, &f->deployment.angle);
    if (st == CS_OK) st = lf_angle(r, v, "delta_deg", false, &f->deployment.delta);
    if (st == CS_OK) st = csi_json_integer(r, v, "steps", false, 1, 100000, &steps);
    if (st == CS_OK) st = csi_json_number(r, v, "perturbation", false, &f->deployment.perturbation);
    if (st == CS_OK) st = csi_json_number(r, v, "shortening", false, &f->shortening);
    if (st == CS_OK && json_object_get(v, "shortening") && !(f->shortening > 0 && f->shortening < 1))
        st = csi_json_fail_key(r, "shortening", CS_ERR_INVALID, "%g is outside (0, 1)", f->shortening);
    if (st == CS_OK && json_object_get(v, "shortening") && (json_object_get(v, "angle_deg") || json_object_get(v, "delta_deg")))
        st = csi_json_fail(r, CS_ERR_PARSE, "give at most one of an angle and 'shortening' (the cables' deployment)");
    if (st == CS_OK && json_object_get(v, "shortening") && !json_object_get(root, "cables"))
        st = csi_json_fail_key(r, "shortening", CS_ERR_INVALID, "a deployment by cables needs 'cables'");
    f->deployment.steps = (int)steps;
    csi_json_pop(r, mark);
    return st;
}

/* "rest": "flat" | "straight", "rest_lengths" (straight: one per segment, m), "rest_length_solve". */
static cs_status lf_read_rest(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const char *rest = NULL;
    const json_t *arr = NULL;
    cs_status st = csi_json_string(r, root, "rest", false, &rest);
    if (st == CS_OK && rest) {
        if (strcmp(rest, "straight") == 0) f->rest = CS_LINKAGE_REST_STRAIGHT;
        else if (strcmp(rest, "flat") != 0)
            st = csi_json_fail_key(r, "rest", CS_ERR_INVALID, "'%s' is not 'flat' or 'straight'", rest);
    }
    if (st == CS_OK) st = csi_json_bool(r, root, "rest_length_solve", false, &f->rest_solve);
    if (st == CS_OK) st = csi_json_array(r, root, "rest_lengths", false, &arr);
    if (st != CS_OK || !arr) return st;
    size_t mark = csi_json_push_key(r, "rest_lengths");
    int64_t ns = 0;
    for (int64_t i = 0; i < f->nrods; ++i) ns += f->rods[i].nseg;
    if (f->rest != CS_LINKAGE_REST_STRAIGHT) st = csi_json_fail(r, CS_ERR_INVALID, "needs \"rest\": \"straight\"");
    else if ((int64_t)json_array_size(arr) != ns)
        st = csi_json_fail(r, CS_ERR_INVALID, "expected %" PRId64 " entries (one per segment), got %zu", ns,
                           json_array_size(arr));
    else if (!(f->rest_lengths = cs_malloc(sizeof(double) * (size_t)ns))) st = csi_scn_nomem(r);
    for (int64_t k = 0; k < ns && st == CS_OK; ++k) {
        size_t inner = csi_json_push_index(r, (size_t)k);
        st = csi_json_as_number(r, json_array_get(arr, (size_t)k), &f->rest_lengths[k]);
        if (st == CS_OK && !(f->rest_lengths[k] > 0 && isfinite(f->rest_lengths[k])))
            st = csi_json_fail(r, CS_ERR_INVALID, "%g must be a finite length > 0", f->rest_lengths[k]);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* "stacking": "sections" | "none" | [[offset A, offset B], ...] one pair per joint (m). */
static cs_status lf_read_stacking(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const json_t *v = json_object_get(root, "stacking");
    if (!v) return CS_OK;
    size_t mark = csi_json_push_key(r, "stacking");
    cs_status st = CS_OK;
    if (json_is_string(v)) {
        const char *m = json_string_value(v);
        if (strcmp(m, "none") == 0) f->stacking = CS_LINKAGE_STACK_NONE;
        else if (strcmp(m, "sections") != 0) st = csi_json_fail(r, CS_ERR_INVALID, "'%s' is not 'sections' or 'none'", m);
    } else if (!json_is_array(v)) {
        st = csi_json_fail(r, CS_ERR_PARSE, "expected 'sections', 'none' or an array, got %s", csi_json_type_name(v));
    } else if ((int64_t)json_array_size(v) != f->njoints) {
        st = csi_json_fail(r, CS_ERR_INVALID, "expected %" PRId64 " offset pairs (one per joint), got %zu", f->njoints,
                           json_array_size(v));
    } else if (!(f->offsets = cs_malloc(sizeof(double) * 2 * (size_t)f->njoints))) {
        st = csi_scn_nomem(r);
    } else {
        f->stacking = CS_LINKAGE_STACK_OFFSETS;
        for (int64_t j = 0; j < f->njoints && st == CS_OK; ++j) {
            size_t inner = csi_json_push_index(r, (size_t)j);
            st = csi_json_as_vector(r, json_array_get(v, (size_t)j), 2, f->offsets + 2 * j);
            csi_json_pop(r, inner);
        }
    }
    csi_json_pop(r, mark);
    return st;
}

/* An array of exactly n number-triples (or flat when triples is false: n numbers) into out. */
static cs_status lf_read_numbers(csi_json_reader *r, const json_t *arr, int64_t n, int width, double *out)
{
    if (!json_is_array(arr)) return csi_json_fail(r, CS_ERR_PARSE, "expected an array, got %s", csi_json_type_name(arr));
    if ((int64_t)json_array_size(arr) != n)
        return csi_json_fail(r, CS_ERR_INVALID, "expected %" PRId64 " entries, got %zu (the state does not belong to "
                          "this linkage)", n, json_array_size(arr));
    cs_status st = CS_OK;
    for (int64_t i = 0; i < n && st == CS_OK; ++i) {
        size_t mark = csi_json_push_index(r, (size_t)i);
        const json_t *e = json_array_get(arr, (size_t)i);
        st = width == 1 ? csi_json_as_number(r, e, out + i) : csi_json_as_vector(r, e, width, out + width * i);
        csi_json_pop(r, mark);
    }
    return st;
}

/* The state is read raw here and checked against the linkage's sizes once it exists. */
static cs_status lf_read_state(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    const json_t *v = NULL;
    cs_status st = csi_json_object(r, root, "state", false, &v);
    if (st != CS_OK || !v) return st;
    f->state_json = v;
    static const char *const keys[] = {"average_angle_deg", "energy", "q", "joint_frames", "material_d1", NULL};
    size_t mark = csi_json_push_key(r, "state");
    double dummy = 0;
    st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_number(r, v, "average_angle_deg", false, &dummy);
    if (st == CS_OK) st = csi_json_number(r, v, "energy", true, &f->state_energy);
    const json_t *a = NULL;
    if (st == CS_OK) st = csi_json_array(r, v, "q", true, &a);
    if (st == CS_OK) st = csi_json_array(r, v, "joint_frames", true, &a);
    if (st == CS_OK) st = csi_json_array(r, v, "material_d1", true, &a);
    csi_json_pop(r, mark);
    f->has_state = st == CS_OK;
    return st;
}

/* Sizes of the built linkage against the state arrays; copies them. */
static cs_status lf_take_state(csi_json_reader *r, cs_linkage_file *f, const cs_linkage *lk)
{
    const json_t *v = f->state_json;
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk), ne = 0;
    for (int64_t s = 0; s < ns; ++s) ne += cs_rod_nedges(cs_linkage_segment_rod(lk, s));
    f->state_q = cs_malloc(sizeof(double) * (size_t)n);
    f->state_frames = cs_malloc(sizeof(double) * 6 * (size_t)nj);
    f->state_d1 = cs_malloc(sizeof(double) * 3 * (size_t)ne);
    if (!f->state_q || !f->state_frames || !f->state_d1) return csi_scn_nomem(r);
    size_t mark = csi_json_push_key(r, "state");
    size_t m2 = csi_json_push_key(r, "q");
    cs_status st = lf_read_numbers(r, json_object_get(v, "q"), n, 1, f->state_q);
    csi_json_pop(r, m2);
    m2 = csi_json_push_key(r, "joint_frames");
    if (st == CS_OK) st = lf_read_numbers(r, json_object_get(v, "joint_frames"), nj, 6, f->state_frames);
    csi_json_pop(r, m2);
    const json_t *d1 = json_object_get(v, "material_d1");
    m2 = csi_json_push_key(r, "material_d1");
    if (st == CS_OK && (int64_t)json_array_size(d1) != ns)
        st = csi_json_fail(r, CS_ERR_INVALID, "expected %" PRId64 " entries (one per segment), got %zu", ns,
                        json_array_size(d1));
    for (int64_t s = 0, o = 0; s < ns && st == CS_OK; ++s) {
        int64_t es = cs_rod_nedges(cs_linkage_segment_rod(lk, s));
        size_t m3 = csi_json_push_index(r, (size_t)s);
        st = lf_read_numbers(r, json_array_get(d1, (size_t)s), es, 3, f->state_d1 + 3 * o);
        csi_json_pop(r, m3);
        o += es;
    }
    csi_json_pop(r, m2);
    csi_json_pop(r, mark);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Definition */

/* Extents of a section below and above its centroid along v (= d2 = the joint normal), for
 * stacking: the rods of a joint touch on the joint plane. */
static void lf_section_extents(const cs_section *sec, cs_linkage_segment_def *d)
{
    const double *uv = NULL;
    int n = cs_section_outline(sec, &uv);
    double lo = 0, hi = 0;
    for (int k = 0; k < n; ++k) lo = fmin(lo, uv[2 * k + 1]), hi = fmax(hi, uv[2 * k + 1]);
    d->extent_below = -lo, d->extent_above = hi;
}

static cs_status lf_build_def(csi_json_reader *r, cs_linkage_file *f)
{
    int64_t ns = 0;
    for (int64_t i = 0; i < f->nrods; ++i) ns += f->rods[i].nseg;
    f->segdefs = cs_calloc((size_t)ns, sizeof *f->segdefs);
    f->stress = cs_calloc((size_t)ns, sizeof *f->stress);
    f->seg_rod = cs_calloc((size_t)ns, sizeof *f->seg_rod);
    f->yield = cs_calloc((size_t)ns, sizeof *f->yield);
    if (!f->segdefs || !f->stress || !f->seg_rod || !f->yield) return csi_scn_nomem(r);
    int64_t s = 0;
    for (int64_t i = 0; i < f->nrods; ++i) {
        const csi_lf_rod *rod = &f->rods[i];
        int64_t m = rod->material >= 0 ? rod->material : f->default_material;
        int64_t c = rod->section >= 0 ? rod->section : f->default_section;
        for (int64_t k = 0; k < rod->nseg; ++k, ++s) {
            cs_linkage_segment_def *d = &f->segdefs[s];
            *d = cs_linkage_segment_def_default();
            int64_t a = k - (rod->has_start ? 1 : 0);
            d->joint_start = a >= 0 ? rod->joints[a] : -1;
            d->joint_end = a + 1 < rod->njoints ? rod->joints[a + 1] : (rod->closed ? rod->joints[0] : -1);
            if (d->joint_start < 0) memcpy(d->free_start, rod->start, sizeof d->free_start);
            if (d->joint_end < 0) memcpy(d->free_end, rod->end, sizeof d->free_end);
            d->npoints = rod->seg_points[k] ? rod->seg_npoints[k] : 0;
            d->points = rod->seg_points[k];
            d->props = csi_scn_edge_props(&f->materials[m], f->sections[c].section);
            d->rod = i;
            if (f->stacking == CS_LINKAGE_STACK_SECTIONS) lf_section_extents(f->sections[c].section, d);
            f->stress[s] = (cs_stress_material){f->sections[c].section, f->materials[m].E, f->materials[m].G};
            f->seg_rod[s] = i;
            f->yield[s] = f->materials[m].yield_stress > 0 ? f->materials[m].yield_stress : NAN;
        }
    }
    f->nsegments = ns;
    bool any_normal = false;
    for (int64_t j = 0; j < f->njoints; ++j) any_normal |= f->has_normal[j];
    if (f->pin_joint < 0 && !(f->attraction > 0)) { /* the joint nearest the centroid */
        double c[3] = {0, 0, 0}, best = INFINITY;
        for (int64_t j = 0; j < f->njoints; ++j)
            for (int k = 0; k < 3; ++k) c[k] += f->positions[3 * j + k] / (double)f->njoints;
        for (int64_t j = 0; j < f->njoints; ++j) {
            double d = lf_dist(c, f->positions + 3 * j);
            if (d < best) best = d, f->pin_joint = j;
        }
    }
    cs_linkage_def *def = &f->def;
    *def = cs_linkage_def_default();
    def->njoints = f->njoints;
    def->joint_positions = f->positions;
    def->joint_normals = any_normal ? f->normals : NULL;
    def->nsegments = ns;
    def->segments = f->segdefs;
    def->edges_per_segment = f->edges_per_segment;
    def->pin_joint = f->pin_joint;
    def->average_angle = true;
    def->nactuated = f->nactuated;
    def->actuated = f->actuated;
    def->rest = f->rest;
    def->segment_rest_lengths = f->rest == CS_LINKAGE_REST_STRAIGHT ? f->rest_lengths : NULL;
    def->joint_offsets = f->stacking == CS_LINKAGE_STACK_OFFSETS ? f->offsets : NULL;
    return CS_OK;
}

/* Build once to catch what only cs_linkage_create checks, and to size a saved state. */
static cs_status lf_try_build(csi_json_reader *r, cs_linkage_file *f)
{
    cs_error e;
    cs_error_clear(&e);
    cs_linkage *lk = cs_linkage_create(&f->def, &e);
    if (!lk) {
        size_t mark = csi_json_push_key(r, "rods");
        cs_status st = csi_json_fail(r, e.status ? e.status : CS_ERR_INVALID, "%s", e.message);
        csi_json_pop(r, mark);
        return st;
    }
    cs_status st = CS_OK;
    if (f->ncables > 0 && cs_linkage_set_cables(lk, f->ncables, f->cables, &e) != CS_OK) {
        size_t mark = csi_json_push_key(r, "cables"); /* the indices against the built linkage */
        st = csi_json_fail(r, e.status, "%s", e.message);
        csi_json_pop(r, mark);
    }
    if (st == CS_OK && f->has_state) st = lf_take_state(r, f, lk);
    cs_linkage_destroy(&lk);
    return st;
}

cs_linkage_model_def cs_linkage_file_model(const cs_linkage_file *f)
{
    return (cs_linkage_model_def){f->rest, f->rest_solve, f->stacking};
}

/* Model fields and the definition's rest state and section extents, as one consistent set. */
static void lf_apply_model(cs_linkage_file *f, cs_linkage_rest rest, bool solve, cs_linkage_stacking stacking,
                           double *rest_lengths)
{
    f->rest = rest, f->rest_solve = solve, f->stacking = stacking, f->rest_lengths = rest_lengths;
    int64_t s = 0;
    for (int64_t i = 0; i < f->nrods; ++i) {
        const csi_lf_rod *rod = &f->rods[i];
        int64_t c = rod->section >= 0 ? rod->section : f->default_section;
        for (int64_t k = 0; k < rod->nseg; ++k, ++s) {
            cs_linkage_segment_def *d = &f->segdefs[s];
            d->extent_below = d->extent_above = 0;
            if (stacking == CS_LINKAGE_STACK_SECTIONS) lf_section_extents(f->sections[c].section, d);
        }
    }
    f->def.rest = rest;
    f->def.segment_rest_lengths = rest == CS_LINKAGE_REST_STRAIGHT ? rest_lengths : NULL;
    f->def.joint_offsets = stacking == CS_LINKAGE_STACK_OFFSETS ? f->offsets : NULL;
}

cs_status cs_linkage_file_set_model(cs_linkage_file *f, const cs_linkage_model_def *m, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!f || !m) return cs_error_set(err, CS_ERR_INVALID, "linkage model: NULL argument");
    if ((m->rest != CS_LINKAGE_REST_FLAT && m->rest != CS_LINKAGE_REST_STRAIGHT) ||
        (m->stacking != CS_LINKAGE_STACK_SECTIONS && m->stacking != CS_LINKAGE_STACK_NONE))
        return cs_error_set(err, CS_ERR_INVALID, "linkage model: unknown rest state or stacking");
    cs_linkage_rest rest0 = f->rest;
    bool solve0 = f->rest_solve;
    cs_linkage_stacking stack0 = f->stacking;
    double *lengths0 = f->rest_lengths;
    /* A file's own rest lengths belong to its rest state. */
    lf_apply_model(f, m->rest, m->rest_length_solve, m->stacking, m->rest == rest0 ? lengths0 : NULL);
    cs_linkage *lk = cs_linkage_create(&f->def, err);
    cs_status st = lk ? CS_OK : (err->status ? err->status : CS_ERR_INVALID);
    cs_linkage_destroy(&lk);
    if (st != CS_OK) lf_apply_model(f, rest0, solve0, stack0, lengths0); /* refused: nothing changes */
    else if (f->rest_lengths != lengths0) cs_free(lengths0);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Top level */

static cs_status lf_read(csi_json_reader *r, const json_t *root, cs_linkage_file *f)
{
    static const char *const keys[] = {"format",    "name",     "description", "materials",  "sections",
                                       "material",  "section",  "edges_per_segment", "joints", "rods",
                                       "actuation", "pin_joint", "attraction", "deployment", "rest",
                                       "rest_lengths", "rest_length_solve", "stacking", "cables", "state", NULL};
    const char *format = NULL, *name = NULL, *desc = NULL;
    cs_status st = csi_json_check_object(r, root, NULL);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_LINKAGE_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                            CS_LINKAGE_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_string(r, root, "name", false, &name);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &desc);
    if (st == CS_OK && name && !(f->name = cs_strdup(name))) st = csi_scn_nomem(r);
    if (st == CS_OK && desc && !(f->description = cs_strdup(desc))) st = csi_scn_nomem(r);
    if (st == CS_OK) st = lf_read_library(r, root, f);
    if (st == CS_OK) st = lf_read_ref(r, root, "material", true, f, false, &f->default_material);
    if (st == CS_OK) st = lf_read_ref(r, root, "section", true, f, true, &f->default_section);
    if (st == CS_OK) st = csi_json_integer(r, root, "edges_per_segment", false, 5, 10000, &f->edges_per_segment);
    if (st == CS_OK) st = lf_read_joints(r, root, f);
    if (st == CS_OK) st = lf_read_rods(r, root, f);
    if (st == CS_OK) st = lf_check_topology(r, f);
    if (st == CS_OK) st = lf_read_actuation(r, root, f);
    if (st == CS_OK && json_object_get(root, "pin_joint")) {
        size_t mark = csi_json_push_key(r, "pin_joint");
        st = lf_read_joint_index(r, json_object_get(root, "pin_joint"), f, &f->pin_joint);
        csi_json_pop(r, mark);
    }
    if (st == CS_OK) st = csi_json_number(r, root, "attraction", false, &f->attraction);
    if (st == CS_OK && !(f->attraction >= 0 && f->attraction <= 1))
        st = csi_json_fail_key(r, "attraction", CS_ERR_INVALID, "%g must be in [0, 1] (thesis: 1e-5)", f->attraction);
    if (st == CS_OK) st = lf_read_deployment(r, root, f);
    if (st == CS_OK) st = lf_read_rest(r, root, f);
    if (st == CS_OK) st = lf_read_stacking(r, root, f);
    if (st == CS_OK) st = csi_cables_read(r, root, &f->cables, &f->ncables);
    if (st == CS_OK) st = lf_read_state(r, root, f);
    if (st == CS_OK) st = lf_build_def(r, f);
    if (st == CS_OK) st = lf_try_build(r, f);
    f->state_json = NULL;
    return st;
}

cs_linkage_file *cs_linkage_file_parse(const char *text, const char *source, cs_error *err)
{
    csi_json_reader r;
    csi_json_init(&r, source ? source : "<linkage>", err);
    if (!text) {
        csi_json_fail(&r, CS_ERR_INVALID, "no linkage text");
        return NULL;
    }
    json_t *root = csi_json_parse(&r, text);
    if (!root) return NULL;
    cs_linkage_file *f = lf_new();
    cs_status st = f ? lf_read(&r, root, f) : csi_scn_nomem(&r);
    json_decref(root);
    if (st != CS_OK) cs_linkage_file_destroy(&f);
    return f;
}

cs_linkage_file *cs_linkage_file_load(const char *path, cs_error *err)
{
    if (!path) {
        cs_error_set(err, CS_ERR_INVALID, "no linkage path");
        return NULL;
    }
    char *text = cs_read_file(path, NULL, err);
    if (!text) return NULL;
    cs_linkage_file *f = cs_linkage_file_parse(text, path, err);
    cs_free(text);
    return f;
}

/* ---------------------------------------------------------------------------------- */
/* OBJ line graph + ElasticRods cross-section */

static cs_status lf_rods_from_obj(csi_json_reader *r, const cs_linkage_obj *obj, cs_linkage_file *f)
{
    const cs_linkage_def *d = &obj->def;
    f->njoints = d->njoints;
    f->positions = cs_malloc(sizeof(double) * 3 * (size_t)d->njoints);
    f->normals = cs_calloc(3 * (size_t)d->njoints, sizeof(double));
    f->has_normal = cs_calloc((size_t)d->njoints, sizeof(bool));
    f->rods = cs_calloc((size_t)(obj->nrods > 0 ? obj->nrods : 1), sizeof *f->rods);
    if (!f->positions || !f->normals || !f->has_normal || !f->rods) return csi_scn_nomem(r);
    memcpy(f->positions, d->joint_positions, sizeof(double) * 3 * (size_t)d->njoints);
    for (int64_t j = 0; j < d->njoints; ++j) f->normals[3 * j + 2] = 1;
    for (int64_t s0 = 0; s0 < d->nsegments;) {
        int64_t s1 = s0;
        while (s1 < d->nsegments && d->segments[s1].rod == d->segments[s0].rod) ++s1;
        csi_lf_rod *rod = &f->rods[f->nrods++];
        rod->material = rod->section = -1;
        rod->nseg = s1 - s0;
        rod->has_start = d->segments[s0].joint_start < 0;
        rod->has_end = d->segments[s1 - 1].joint_end < 0;
        if (rod->has_start) memcpy(rod->start, d->segments[s0].free_start, sizeof rod->start);
        if (rod->has_end) memcpy(rod->end, d->segments[s1 - 1].free_end, sizeof rod->end);
        rod->joints = cs_malloc(sizeof(int64_t) * (size_t)(rod->nseg + 1));
        rod->seg_points = cs_calloc((size_t)rod->nseg, sizeof(double *));
        rod->seg_npoints = cs_calloc((size_t)rod->nseg, sizeof(int64_t));
        if (!rod->joints || !rod->seg_points || !rod->seg_npoints) return csi_scn_nomem(r);
        for (int64_t s = s0; s < s1; ++s) {
            const cs_linkage_segment_def *sd = &d->segments[s];
            if (sd->joint_start >= 0 && (rod->njoints == 0 || rod->joints[rod->njoints - 1] != sd->joint_start))
                rod->joints[rod->njoints++] = sd->joint_start;
            if (sd->joint_end >= 0) rod->joints[rod->njoints++] = sd->joint_end;
            if (sd->npoints > 0) {
                double *p = cs_malloc(sizeof(double) * 3 * (size_t)sd->npoints);
                if (!p) return csi_scn_nomem(r);
                memcpy(p, sd->points, sizeof(double) * 3 * (size_t)sd->npoints);
                rod->seg_points[s - s0] = p, rod->seg_npoints[s - s0] = sd->npoints;
            }
        }
        /* a closed rod (its chain returns to its first joint) lists that joint once */
        if (!rod->has_start && !rod->has_end && rod->nseg >= 2 && rod->joints[rod->njoints - 1] == rod->joints[0])
            rod->closed = true, --rod->njoints;
        if ((rod->closed ? rod->njoints : rod->njoints - 1 + rod->has_start + rod->has_end) != rod->nseg)
            return csi_json_fail(r, CS_ERR_INVALID, "rod %" PRId64 ": segments are not chained", f->nrods - 1);
        s0 = s1;
    }
    f->edges_per_segment = d->edges_per_segment;
    return CS_OK;
}

/* The edge stiffnesses of the cross-section file, checked here so that a problem names the
 * file's field: "young" when the modulus itself cannot be computed with, else "params" (the
 * section's own magnitudes are checked by cs_section_create, but their products with E too). */
static cs_status lf_check_obj_props(csi_json_reader *r, const cs_section_json *sj, double E,
                                    const cs_rod_edge_props *p)
{
    if (!(E >= CS_ROD_STIFFNESS_MIN && E <= CS_ROD_STIFFNESS_MAX))
        return csi_json_fail_key(r, "young", CS_ERR_INVALID, "%g MPa is outside [%g, %g] MPa", sj->young,
                                 CS_ROD_STIFFNESS_MIN * 1e-6, CS_ROD_STIFFNESS_MAX * 1e-6);
    const double v[4] = {p->EA, p->B[0], p->B[2], p->GJ};
    const char *what[4] = {"axial stiffness E A", "bending stiffness E I_uu", "bending stiffness E I_vv",
                           "torsional stiffness G J"};
    for (int k = 0; k < 4; ++k)
        if (!(v[k] >= CS_ROD_STIFFNESS_MIN && v[k] <= CS_ROD_STIFFNESS_MAX))
            return csi_json_fail_key(r, "params", CS_ERR_INVALID,
                                     "with young %g MPa, the %s of a %g x %g rectangle is %g, outside [%g, %g]",
                                     sj->young, what[k], sj->section.width, sj->section.height, v[k],
                                     CS_ROD_STIFFNESS_MIN, CS_ROD_STIFFNESS_MAX);
    return CS_OK;
}

cs_linkage_file *cs_linkage_file_from_obj_text(const char *obj_text, const char *obj_source,
                                               const char *section_text, const char *section_source, cs_error *err)
{
    csi_json_use_allocator();
    if (!obj_text || !section_text) {
        cs_error_set(err, CS_ERR_INVALID, "linkage OBJ import needs an OBJ text and a cross-section JSON text");
        return NULL;
    }
    const char *obj_src = obj_source ? obj_source : "<obj>", *sec_src = section_source ? section_source : "<cross-section>";
    cs_section_json sj;
    if (cs_section_json_parse(section_text, sec_src, &sj, err) != CS_OK) return NULL;
    cs_linkage_obj_def od = cs_linkage_obj_def_default();
    const double E = sj.young * 1e6; /* MPa */
    csi_json_reader r;
    csi_json_init(&r, sec_src, err);
    cs_error e;
    cs_error_clear(&e);
    cs_section *probe = cs_section_create(&sj.section, &e);
    if (!probe) {
        /* width and height are the file's params: report there, with the file's name */
        csi_json_fail_key(&r, "params", e.status ? e.status : CS_ERR_INVALID, "%s", e.message);
        return NULL;
    }
    od.props = (cs_rod_edge_props){0};
    {
        const cs_section_props *sp = cs_section_properties(probe);
        od.props.EA = E * sp->area;
        od.props.B[0] = E * sp->I_uu, od.props.B[1] = E * sp->I_uv, od.props.B[2] = E * sp->I_vv;
        od.props.GJ = E / (2 * (1 + sj.poisson)) * sp->J;
    }
    cs_section_destroy(&probe);
    if (lf_check_obj_props(&r, &sj, E, &od.props) != CS_OK) return NULL;
    cs_linkage_obj obj;
    if (cs_linkage_def_from_obj_text(obj_text, obj_src, &od, &obj, err) != CS_OK) return NULL;
    /* The material and section as a cshell.linkage/1 library, read by the shared readers. */
    json_t *root = json_pack("{s:{s:{s:f,s:f}},s:{s:{s:s,s:f,s:f}}}", "materials", "elasticrods", "E", E, "nu",
                             sj.poisson, "sections", "elasticrods", "type", "rectangle", "width", sj.section.width,
                             "height", sj.section.height);
    cs_linkage_file *f = lf_new();
    cs_status st = root && f ? CS_OK : csi_scn_nomem(&r);
    if (st == CS_OK) st = lf_read_library(&r, root, f);
    if (st == CS_OK) {
        csi_json_init(&r, obj_src, err);
        st = lf_rods_from_obj(&r, &obj, f);
    }
    if (st == CS_OK) st = lf_check_topology(&r, f);
    /* X-shells are straight strips: straight rest rods whose lengths relax the assembled state, as
     * the reference X-shell tools build them (Panetta et al. 2019), stacked as assembled. */
    if (f) f->rest = CS_LINKAGE_REST_STRAIGHT, f->rest_solve = true;
    if (st == CS_OK) st = lf_build_def(&r, f);
    if (st == CS_OK) st = lf_try_build(&r, f);
    if (root) json_decref(root);
    cs_linkage_obj_free(&obj);
    if (st != CS_OK) cs_linkage_file_destroy(&f);
    return f;
}

cs_linkage_file *cs_linkage_file_from_obj(const char *obj_path, const char *section_json_path, cs_error *err)
{
    if (!obj_path || !section_json_path) {
        cs_error_set(err, CS_ERR_INVALID, "linkage OBJ import needs an OBJ file and a cross-section JSON file");
        return NULL;
    }
    /* the cross-section first: its problems are reported before the (larger) OBJ is read */
    char *sec = cs_read_file(section_json_path, NULL, err);
    char *obj = sec ? cs_read_file(obj_path, NULL, err) : NULL;
    cs_linkage_file *f = obj ? cs_linkage_file_from_obj_text(obj, obj_path, sec, section_json_path, err) : NULL;
    cs_free(obj);
    cs_free(sec);
    return f;
}
