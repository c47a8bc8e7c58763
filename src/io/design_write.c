/* Writing of "cshell.design/1" files (the reader: design_format.c; the format:
 * docs/formats.md). The text is laid out by hand, one node or one segment's offsets per line,
 * numbers with %.10g (sub-nanometre for metre-sized layouts; magnitudes below 1e-13 written
 * as 0, so that a -0 or a rounding residue never shows), keys in a fixed order: the same
 * definition always gives the same bytes. The text is parsed back by the reader before it is
 * written (a file that cshell cannot read is never written), then written atomically. */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/io.h"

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

/* A growing text buffer; after a failure (out of memory) every append is a no-op. */
typedef struct dw_buf {
    char *s;
    size_t n, cap;
    bool failed;
} dw_buf;

static void dw_put(dw_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void dw_put(dw_buf *b, const char *fmt, ...)
{
    if (b->failed) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int m = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (m < 0) {
            b->failed = true;
            return;
        }
        if (b->s && b->n + (size_t)m < b->cap) {
            b->n += (size_t)m;
            return;
        }
        size_t cap = b->cap ? b->cap : 4096;
        while (cap <= b->n + (size_t)m) cap *= 2;
        char *s = cs_realloc(b->s, cap);
        if (!s) {
            b->failed = true;
            return;
        }
        b->s = s, b->cap = cap;
    }
}

/* A JSON string literal (control characters escaped as \u00XX). */
static void dw_string(dw_buf *b, const char *s)
{
    dw_put(b, "\"");
    for (const unsigned char *p = (const unsigned char *)s; *p; ++p) {
        if (*p == '"' || *p == '\\') dw_put(b, "\\%c", *p);
        else if (*p < 0x20) dw_put(b, "\\u%04x", *p);
        else dw_put(b, "%c", *p);
    }
    dw_put(b, "\"");
}

/* A number: %.10g, tiny magnitudes (and -0) as 0. */
static void dw_num(dw_buf *b, double v)
{
    if (fabs(v) < 1e-13) v = 0;
    dw_put(b, "%.10g", v);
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
    dw_buf b = {NULL, 0, 0, false};
    dw_put(&b, "{\n  \"format\": \"%s\",\n", CS_DESIGN_FORMAT);
    if (d->name) dw_put(&b, "  \"name\": "), dw_string(&b, d->name), dw_put(&b, ",\n");
    if (d->description) dw_put(&b, "  \"description\": "), dw_string(&b, d->description), dw_put(&b, ",\n");
    dw_put(&b, "  \"materials\": {"), dw_string(&b, d->material_name), dw_put(&b, ": {\"E\": ");
    dw_num(&b, d->E), dw_put(&b, ", \"nu\": "), dw_num(&b, d->nu);
    if (d->density > 0) dw_put(&b, ", \"density\": "), dw_num(&b, d->density);
    dw_put(&b, "}},\n  \"sections\": {"), dw_string(&b, d->section_name);
    dw_put(&b, ": {\"type\": \"rectangle\", \"width\": "), dw_num(&b, d->width);
    dw_put(&b, ", \"height\": "), dw_num(&b, d->height), dw_put(&b, "}},\n");
    dw_put(&b, "  \"material\": "), dw_string(&b, d->material_name), dw_put(&b, ",\n");
    dw_put(&b, "  \"section\": "), dw_string(&b, d->section_name), dw_put(&b, ",\n");
    dw_put(&b, "  \"control_points\": %" PRId64 ",\n  \"edges_per_segment\": %" PRId64 ",\n", d->control_points,
              d->edges_per_segment);
    dw_put(&b, "  \"nodes\": [\n");
    for (int64_t i = 0; i < d->nnodes; ++i) {
        dw_put(&b, "    ["), dw_num(&b, d->xy[2 * i]), dw_put(&b, ", "), dw_num(&b, d->xy[2 * i + 1]);
        dw_put(&b, "]%s\n", i + 1 < d->nnodes ? "," : "");
    }
    dw_put(&b, "  ],\n  \"curves\": [\n");
    int64_t nseg = 0;
    for (int64_t c = 0; c < d->ncurves; ++c) {
        dw_put(&b, "    [");
        for (int64_t k = 0; k < d->curves[c].nnodes; ++k)
            dw_put(&b, "%s%" PRId64, k ? ", " : "", d->curves[c].nodes[k]);
        dw_put(&b, "]%s\n", c + 1 < d->ncurves ? "," : "");
        nseg += d->curves[c].nnodes > 1 ? d->curves[c].nnodes - 1 : 0;
    }
    dw_put(&b, "  ]");
    if (d->offsets && d->control_points > 0 && nseg > 0) {
        dw_put(&b, ",\n  \"offsets\": [\n");
        for (int64_t s = 0; s < nseg; ++s) {
            dw_put(&b, "    [");
            for (int64_t i = 0; i < d->control_points; ++i)
                dw_put(&b, "%s", i ? ", " : ""), dw_num(&b, d->offsets[s * d->control_points + i]);
            dw_put(&b, "]%s\n", s + 1 < nseg ? "," : "");
        }
        dw_put(&b, "  ]");
    }
    if (d->nactuated > 0 && d->actuated) {
        dw_put(&b, ",\n  \"actuation\": {\"nodes\": [");
        for (int64_t i = 0; i < d->nactuated; ++i) dw_put(&b, "%s%" PRId64, i ? ", " : "", d->actuated[i]);
        dw_put(&b, "]}");
    }
    if (d->pin_node >= 0) dw_put(&b, ",\n  \"pin_node\": %" PRId64, d->pin_node);
    bool angle = isfinite(d->deploy_angle_deg), delta = isfinite(d->deploy_delta_deg);
    if (angle || delta || d->deploy_steps > 0 || d->deploy_perturbation != 0) {
        const char *sep = "";
        dw_put(&b, ",\n  \"deployment\": {");
        if (angle) dw_put(&b, "\"angle_deg\": "), dw_num(&b, d->deploy_angle_deg), sep = ", ";
        if (delta) dw_put(&b, "%s\"delta_deg\": ", sep), dw_num(&b, d->deploy_delta_deg), sep = ", ";
        if (d->deploy_steps > 0) dw_put(&b, "%s\"steps\": %d", sep, d->deploy_steps), sep = ", ";
        if (d->deploy_perturbation != 0) dw_put(&b, "%s\"perturbation\": ", sep), dw_num(&b, d->deploy_perturbation);
        dw_put(&b, "}");
    }
    dw_put(&b, "\n}\n");
    if (b.failed) {
        cs_free(b.s);
        cs_error_set(err, CS_ERR_NOMEM, "design writer: out of memory");
        return NULL;
    }
    return b.s;
}

cs_status cs_design_file_write(const cs_design_write_def *d, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "design writer: no path");
    char *text = cs_design_file_format_text(d, err);
    if (!text) return err ? err->status : CS_ERR_INVALID;
    cs_design_file *f = cs_design_file_parse(text, path, err);
    if (!f) {
        cs_free(text);
        return err ? err->status : CS_ERR_INVALID;
    }
    cs_design_file_destroy(&f);
    cs_status st = cs_write_file_atomic(path, text, strlen(text), err);
    cs_free(text);
    return st;
}
