/* Writing of "cshell.design/1" files (the reader: design_format.c; the format:
 * docs/formats.md). The text is laid out by hand, one node or one segment's offsets per line,
 * numbers with %.10g (sub-nanometre for metre-sized layouts; magnitudes below 1e-13 written
 * as 0, so that a -0 or a rounding residue never shows), keys in a fixed order: the same
 * definition always gives the same bytes. The text is parsed back by the reader before it is
 * written (a file that cshell cannot read is never written), then written atomically.
 *
 * A loaded file written back with new variables (cs_design_file_format_q, for design
 * optimization) keeps its keys in their order and their values as read (jansson, %.17g);
 * the new nodes and offsets are written exactly (the shortest of %.15g, %.16g, %.17g that
 * reads back to the same double). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/io.h"
#include "io/design_format_internal.h"
#include "io/json_read.h"
#include "io/text_buf.h"

cs_design_write_def cs_design_write_def_default(void)
{
    cs_design_write_def d;
    memset(&d, 0, sizeof d);
    d.material_name = "beam", d.section_name = "beam";
    d.E = 26e9, d.nu = 0.28, d.density = 1900;
    d.width = 0.010, d.height = 0.0015;
    d.control_points = 1, d.edges_per_segment = 10;
    d.deploy_angle_deg = NAN, d.deploy_delta_deg = NAN, d.deploy_steps = 0;
    d.pin_node = -1;
    return d;
}

/* A number: %.10g, tiny magnitudes (and -0) as 0. */
static void dw_num(csi_text_buf *b, double v)
{
    if (fabs(v) < 1e-13) v = 0;
    csi_text_put(b, "%.10g", v);
}

static cs_status dw_check(const cs_design_write_def *d, cs_error *err)
{
    if (!d) return cs_error_set(err, CS_ERR_INVALID, "design writer: NULL definition");
    if (d->nnodes < 2 || !d->xy) return cs_error_set(err, CS_ERR_INVALID, "design writer: needs at least two nodes");
    if (d->ncurves < 1 || !d->curves) return cs_error_set(err, CS_ERR_INVALID, "design writer: needs at least one curve");
    if (!d->material_name || !*d->material_name || !d->section_name || !*d->section_name)
        return cs_error_set(err, CS_ERR_INVALID, "design writer: empty material or section name");
    double v[5] = {d->E, d->nu, d->density, d->width, d->height};
    for (int i = 0; i < 5; ++i)
        if (!isfinite(v[i])) return cs_error_set(err, CS_ERR_INVALID, "design writer: material or section not finite");
    for (int64_t i = 0; i < 2 * d->nnodes; ++i)
        if (!isfinite(d->xy[i])) return cs_error_set(err, CS_ERR_INVALID, "design writer: node %" PRId64 " is not finite", i / 2);
    return CS_OK;
}

char *cs_design_file_format_text(const cs_design_write_def *d, cs_error *err)
{
    if (dw_check(d, err) != CS_OK) return NULL;
    csi_text_buf b = {NULL, 0, 0, false};
    csi_text_put(&b, "{\n  \"format\": \"%s\",\n", CS_DESIGN_FORMAT);
    if (d->name) csi_text_put(&b, "  \"name\": "), csi_text_string(&b, d->name), csi_text_put(&b, ",\n");
    if (d->description) csi_text_put(&b, "  \"description\": "), csi_text_string(&b, d->description), csi_text_put(&b, ",\n");
    csi_text_put(&b, "  \"materials\": {"), csi_text_string(&b, d->material_name), csi_text_put(&b, ": {\"E\": ");
    dw_num(&b, d->E), csi_text_put(&b, ", \"nu\": "), dw_num(&b, d->nu);
    if (d->density > 0) csi_text_put(&b, ", \"density\": "), dw_num(&b, d->density);
    csi_text_put(&b, "}},\n  \"sections\": {"), csi_text_string(&b, d->section_name);
    csi_text_put(&b, ": {\"type\": \"rectangle\", \"width\": "), dw_num(&b, d->width);
    csi_text_put(&b, ", \"height\": "), dw_num(&b, d->height), csi_text_put(&b, "}},\n");
    csi_text_put(&b, "  \"material\": "), csi_text_string(&b, d->material_name), csi_text_put(&b, ",\n");
    csi_text_put(&b, "  \"section\": "), csi_text_string(&b, d->section_name), csi_text_put(&b, ",\n");
    csi_text_put(&b, "  \"control_points\": %" PRId64 ",\n  \"edges_per_segment\": %" PRId64 ",\n", d->control_points,
              d->edges_per_segment);
    csi_text_put(&b, "  \"nodes\": [\n");
    for (int64_t i = 0; i < d->nnodes; ++i) {
        csi_text_put(&b, "    ["), dw_num(&b, d->xy[2 * i]), csi_text_put(&b, ", "), dw_num(&b, d->xy[2 * i + 1]);
        csi_text_put(&b, "]%s\n", i + 1 < d->nnodes ? "," : "");
    }
    csi_text_put(&b, "  ],\n  \"curves\": [\n");
    int64_t nseg = 0;
    for (int64_t c = 0; c < d->ncurves; ++c) {
        csi_text_put(&b, "    [");
        for (int64_t k = 0; k < d->curves[c].nnodes; ++k)
            csi_text_put(&b, "%s%" PRId64, k ? ", " : "", d->curves[c].nodes[k]);
        if (d->curves[c].closed && d->curves[c].nnodes > 0) /* a closed curve: its first node again */
            csi_text_put(&b, ", %" PRId64, d->curves[c].nodes[0]);
        csi_text_put(&b, "]%s\n", c + 1 < d->ncurves ? "," : "");
        nseg += d->curves[c].nnodes > 1 ? cs_design_curve_nsegments(&d->curves[c]) : 0;
    }
    csi_text_put(&b, "  ]");
    if (d->offsets && d->control_points > 0 && nseg > 0) {
        csi_text_put(&b, ",\n  \"offsets\": [\n");
        for (int64_t s = 0; s < nseg; ++s) {
            csi_text_put(&b, "    [");
            for (int64_t i = 0; i < d->control_points; ++i)
                csi_text_put(&b, "%s", i ? ", " : ""), dw_num(&b, d->offsets[s * d->control_points + i]);
            csi_text_put(&b, "]%s\n", s + 1 < nseg ? "," : "");
        }
        csi_text_put(&b, "  ]");
    }
    if (d->nactuated > 0 && d->actuated) {
        csi_text_put(&b, ",\n  \"actuation\": {\"nodes\": [");
        for (int64_t i = 0; i < d->nactuated; ++i) csi_text_put(&b, "%s%" PRId64, i ? ", " : "", d->actuated[i]);
        csi_text_put(&b, "]}");
    }
    if (d->pin_node >= 0) csi_text_put(&b, ",\n  \"pin_node\": %" PRId64, d->pin_node);
    bool angle = isfinite(d->deploy_angle_deg), delta = isfinite(d->deploy_delta_deg);
    if (angle || delta || d->deploy_steps > 0 || d->deploy_perturbation != 0) {
        const char *sep = "";
        csi_text_put(&b, ",\n  \"deployment\": {");
        if (angle) csi_text_put(&b, "\"angle_deg\": "), dw_num(&b, d->deploy_angle_deg), sep = ", ";
        if (delta) csi_text_put(&b, "%s\"delta_deg\": ", sep), dw_num(&b, d->deploy_delta_deg), sep = ", ";
        if (d->deploy_steps > 0) csi_text_put(&b, "%s\"steps\": %d", sep, d->deploy_steps), sep = ", ";
        if (d->deploy_perturbation != 0) csi_text_put(&b, "%s\"perturbation\": ", sep), dw_num(&b, d->deploy_perturbation);
        csi_text_put(&b, "}");
    }
    if (d->symmetry_rotations > 0) {
        csi_text_put(&b, ",\n  \"symmetry\": {\"rotations\": %" PRId64 ", \"centre\": [", d->symmetry_rotations);
        dw_num(&b, d->symmetry_centre[0]), csi_text_put(&b, ", "), dw_num(&b, d->symmetry_centre[1]), csi_text_put(&b, "]}");
    }
    csi_text_put(&b, "\n}\n");
    if (b.failed) {
        cs_free(b.s);
        cs_error_set(err, CS_ERR_NOMEM, "design writer: out of memory");
        return NULL;
    }
    return b.s;
}

/* text when the reader accepts it (source names it in messages), else NULL with the reader's
 * error (text freed). */
static char *dw_loads(char *text, const char *source, cs_error *err)
{
    cs_design_file *f = text ? cs_design_file_parse(text, source, err) : NULL;
    if (!f) {
        cs_free(text);
        return NULL;
    }
    cs_design_file_destroy(&f);
    return text;
}

/* Write text atomically to path and free it; NULL text: the status already in err. */
static cs_status dw_write(char *text, const char *path, cs_error *err)
{
    if (!text) return err->status != CS_OK ? err->status : CS_ERR_INVALID;
    cs_status st = cs_write_file_atomic(path, text, strlen(text), err);
    cs_free(text);
    return st;
}

cs_status cs_design_file_write(const cs_design_write_def *d, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "design writer: no path");
    return dw_write(dw_loads(cs_design_file_format_text(d, err), path, err), path, err);
}

/* ---------------------------------------------------------------------------------- */
/* A loaded file with new variables */

/* value of a kept key on one line (jansson: ", " and ": " separators without JSON_INDENT or
 * JSON_COMPACT; %.17g); arrays of arrays or objects (curves) one element per line. */
static void dw_json(csi_text_buf *b, const json_t *value)
{
    const size_t flags = JSON_ENCODE_ANY | JSON_REAL_PRECISION(17);
    size_t n = json_is_array(value) ? json_array_size(value) : 0;
    bool rows = n > 0;
    for (size_t i = 0; i < n; ++i) rows = rows && (json_is_array(json_array_get(value, i)) || json_is_object(json_array_get(value, i)));
    for (size_t i = 0; i < (rows ? n : 1); ++i) {
        char *s = json_dumps(rows ? json_array_get(value, i) : value, flags);
        if (!s) {
            b->failed = true;
            return;
        }
        if (rows) csi_text_put(b, "%s    %s%s", i ? ",\n" : "[\n", s, i + 1 < n ? "" : "\n  ]");
        else csi_text_put(b, "%s", s);
        cs_free(s);
    }
}

/* "offsets" from q: k per segment, segments numbered curve by curve along each curve
 * (cs_design_offset_index, as the reader fills them). */
static void dw_offsets(csi_text_buf *b, const cs_design *d, const double *q)
{
    int64_t ns = cs_design_nsegments(d), k = cs_design_control_points(d);
    csi_text_put(b, "[\n");
    for (int64_t s = 0; s < ns; ++s) {
        const double *o = q + cs_design_offset_index(d, s);
        csi_text_put(b, "    [");
        for (int64_t i = 0; i < k; ++i) csi_text_put(b, "%s", i ? ", " : ""), csi_text_exact(b, o[i]);
        csi_text_put(b, "]%s\n", s + 1 < ns ? "," : "");
    }
    csi_text_put(b, "  ]");
}

/* Whether q still has the file's symmetry (Q(reduce(q)) = q to 1e-9 of the layout's extent): a design
 * optimized without it keeps its "symmetry" key only if it stayed symmetric. */
static bool keeps_symmetry(const cs_design_file *f, const double *q)
{
    const cs_design_symmetry *s = cs_design_file_symmetry(f);
    if (!s) return false;
    int64_t n = cs_design_nvars(cs_design_file_design(f));
    double *z = cs_malloc(sizeof(double) * (size_t)(cs_design_symmetry_nvars(s) + n)), size = 0;
    if (!z) return true; /* out of memory: the reader's check on the text decides */
    double off = cs_design_symmetry_project(s, q, z, z + cs_design_symmetry_nvars(s));
    for (int64_t i = 0; i < n; ++i) size = fmax(size, fabs(q[i]));
    cs_free(z);
    return off <= 1e-9 * size;
}

char *cs_design_file_format_q(const cs_design_file *f, const double *q, cs_error *err)
{
    if (!f || !q) {
        cs_error_set(err, CS_ERR_INVALID, "design writer: NULL design file or variables");
        return NULL;
    }
    const char *src = csi_design_file_source(f);
    const cs_design *d = cs_design_file_design(f);
    int64_t n = cs_design_nvars(d), nn = cs_design_nnodes(d);
    for (int64_t i = 0; i < n; ++i)
        if (!isfinite(q[i])) {
            cs_error_set(err, CS_ERR_INVALID, "%s: design variable q[%" PRId64 "] is not finite (%g)", src, i, q[i]);
            return NULL;
        }
    csi_json_use_allocator(); /* json_dumps text is released with cs_free */
    /* json_dumps may drop a key whose text it failed to append and still return the rest
     * (csi_json_dump): any failed allocation from here on is out of memory */
    uint64_t failures = cs_alloc_stats_get().failures;
    const json_t *root = csi_design_file_json(f);
    /* offsets where the file had them, else after the curves (left out only when k = 0) */
    bool offsets = json_object_get(root, "offsets") || cs_design_control_points(d) > 0;
    csi_text_buf b = {NULL, 0, 0, false};
    const char *key, *sep = "{\n";
    const json_t *v;
    bool keep_symmetry = keeps_symmetry(f, q);
    json_object_foreach ((json_t *)root, key, v) {
        if (strcmp(key, "symmetry") == 0 && !keep_symmetry) continue;
        csi_text_put(&b, "%s  ", sep), csi_text_string(&b, key), csi_text_put(&b, ": "), sep = ",\n";
        if (strcmp(key, "nodes") == 0) {
            csi_text_put(&b, "[\n");
            for (int64_t i = 0; i < nn; ++i) {
                csi_text_put(&b, "    ["), csi_text_exact(&b, q[2 * i]), csi_text_put(&b, ", "), csi_text_exact(&b, q[2 * i + 1]);
                csi_text_put(&b, "]%s\n", i + 1 < nn ? "," : "");
            }
            csi_text_put(&b, "  ]");
        } else if (strcmp(key, "offsets") == 0) {
            dw_offsets(&b, d, q);
        } else {
            dw_json(&b, v);
        }
        if (strcmp(key, "curves") == 0 && offsets && !json_object_get(root, "offsets"))
            csi_text_put(&b, ",\n  \"offsets\": "), dw_offsets(&b, d, q);
    }
    csi_text_put(&b, "\n}\n");
    if (b.failed || cs_alloc_stats_get().failures != failures) {
        cs_free(b.s);
        cs_error_set(err, CS_ERR_NOMEM, "design writer: out of memory");
        return NULL;
    }
    return dw_loads(b.s, src, err);
}

cs_status cs_design_file_write_q(const cs_design_file *f, const double *q, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: the status is read from it */
    if (!err) err = &scratch;
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "design writer: no path");
    return dw_write(cs_design_file_format_q(f, q, err), path, err);
}
