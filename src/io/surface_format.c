/* "cshell.surface/1" files: a B-spline patch as JSON (design note in cshell/surface_format.h; the
 * format: docs/formats.md). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/surface_format.h"
#include "geom/surface_internal.h"
#include "io/json_read.h"
#include "io/material_section.h"
#include "io/text_buf.h"

static const char *const dir_key[2][2] = {{"degree_u", "knots_u"}, {"degree_v", "knots_v"}};

/* A matrix of n_v rows of n_u entries (control_points: points of 3 numbers; weights: numbers)
 * into out (n_u n_v entries of dim numbers, row j at j n_u). The first matrix read sets the shape
 * (*nu, *nv = 0 on entry), later ones must match it. */
static cs_status read_rows(csi_json_reader *r, const json_t *arr, const char *key, int dim, int64_t *nu, int64_t *nv,
                           double **out)
{
    size_t mark = csi_json_push_key(r, key);
    cs_status st = CS_OK;
    int64_t rows = (int64_t)json_array_size(arr);
    if (!json_is_array(arr))
        st = csi_json_fail(r, CS_ERR_PARSE, "expected an array of rows, got %s", csi_json_type_name(arr));
    else if (*nv > 0 && rows != *nv)
        st = csi_json_fail(r, CS_ERR_INVALID, "has %lld rows, but control_points has %lld (one per control point along v)",
                           (long long)rows, (long long)*nv);
    else if (rows < 2 || rows > CS_SURFACE_MAX_CONTROL)
        st = csi_json_fail(r, CS_ERR_INVALID, "has %lld rows of control points: needs 2..%d", (long long)rows,
                           CS_SURFACE_MAX_CONTROL);
    for (int64_t j = 0; j < rows && st == CS_OK; ++j) {
        size_t inner = csi_json_push_index(r, (size_t)j);
        const json_t *row = json_array_get(arr, (size_t)j);
        int64_t len = (int64_t)json_array_size(row);
        if (!json_is_array(row)) {
            st = csi_json_fail(r, CS_ERR_PARSE, "expected an array (a row along u), got %s", csi_json_type_name(row));
        } else if (*nu > 0 && len != *nu) {
            st = csi_json_fail(r, CS_ERR_INVALID, "has %lld entries, but %s has %lld (one per control point along u)",
                               (long long)len, j > 0 && *nv == 0 ? "row 0" : "each row of control_points",
                               (long long)*nu);
        } else if (len < 2 || len > CS_SURFACE_MAX_CONTROL || len * rows > CS_SURFACE_MAX_POINTS) {
            st = csi_json_fail(r, CS_ERR_INVALID, "has %lld entries: needs 2..%d (and at most %d control points in all)",
                               (long long)len, CS_SURFACE_MAX_CONTROL, CS_SURFACE_MAX_POINTS);
        } else if (!*out) {
            *nu = len;
            *out = cs_malloc(sizeof(double) * (size_t)(dim * len * rows));
            if (!*out) st = csi_scn_nomem(r);
        }
        for (int64_t i = 0; i < len && st == CS_OK; ++i) {
            size_t e = csi_json_push_index(r, (size_t)i);
            const json_t *v = json_array_get(row, (size_t)i);
            double *o = *out + dim * (j * *nu + i);
            st = dim == 1 ? csi_json_as_number(r, v, o) : csi_json_as_vector(r, v, dim, o);
            csi_json_pop(r, e);
        }
        csi_json_pop(r, inner);
    }
    if (st == CS_OK && *nv == 0) *nv = rows;
    csi_json_pop(r, mark);
    return st;
}

/* The knot vector of direction d: n + p + 1 numbers. */
static cs_status read_knots(csi_json_reader *r, const json_t *root, int d, int p, int64_t n, double **out)
{
    const json_t *arr = NULL;
    const char *key = dir_key[d][1];
    cs_status st = csi_json_array(r, root, key, true, &arr);
    if (st != CS_OK) return st;
    int64_t want = n + p + 1;
    if ((int64_t)json_array_size(arr) != want)
        return csi_json_fail_key(r, key, CS_ERR_INVALID, "has %zu knots, but %s %d with %lld control points along %s "
                                 "needs %lld (control points + degree + 1)", json_array_size(arr), dir_key[d][0], p,
                                 (long long)n, d ? "v" : "u", (long long)want);
    *out = cs_malloc(sizeof(double) * (size_t)want);
    if (!*out) return csi_scn_nomem(r);
    size_t mark = csi_json_push_key(r, key);
    for (int64_t k = 0; k < want && st == CS_OK; ++k) {
        size_t e = csi_json_push_index(r, (size_t)k);
        st = csi_json_as_number(r, json_array_get(arr, (size_t)k), *out + k);
        csi_json_pop(r, e);
    }
    csi_json_pop(r, mark);
    return st;
}

/* The patch's own check, worded with the file's field. */
static cs_status check_def(csi_json_reader *r, const cs_surface_def *def)
{
    csi_surface_issue is;
    if (csi_surface_check(def, &is)) return CS_OK;
    char where[64];
    switch (is.field) {
    case CSI_SURFACE_DEGREE: snprintf(where, sizeof where, "%s", dir_key[is.dir][0]); break;
    case CSI_SURFACE_KNOT: snprintf(where, sizeof where, "%s[%lld]", dir_key[is.dir][1], (long long)is.index); break;
    case CSI_SURFACE_KNOTS: snprintf(where, sizeof where, "%s", dir_key[is.dir][1]); break;
    case CSI_SURFACE_WEIGHT: snprintf(where, sizeof where, "weights[%lld][%lld]", (long long)is.j, (long long)is.i); break;
    case CSI_SURFACE_POINT:
        snprintf(where, sizeof where, "control_points[%lld][%lld]", (long long)is.j, (long long)is.i);
        break;
    default: snprintf(where, sizeof where, "control_points"); break;
    }
    size_t mark = csi_json_push_key(r, where);
    cs_status st = csi_json_fail(r, CS_ERR_INVALID, "%s", is.text);
    csi_json_pop(r, mark);
    return st;
}

static cs_surface *read_surface(csi_json_reader *r, const json_t *root)
{
    static const char *const keys[] = {"format",  "name",    "description",    "degree_u", "degree_v",
                                       "knots_u", "knots_v", "control_points", "weights",  NULL};
    const char *format = NULL, *text = NULL;
    cs_status st = csi_json_check_object(r, root, NULL);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_SURFACE_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                               CS_SURFACE_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_string(r, root, "name", false, &text);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &text);
    int64_t deg[2] = {0, 0}, n[2] = {0, 0};
    for (int d = 0; d < 2 && st == CS_OK; ++d)
        st = csi_json_integer(r, root, dir_key[d][0], true, 1, CS_SURFACE_MAX_DEGREE, &deg[d]);
    const json_t *cp = NULL, *wj = NULL;
    double *P = NULL, *W = NULL, *t[2] = {NULL, NULL};
    if (st == CS_OK) st = csi_json_array(r, root, "control_points", true, &cp);
    if (st == CS_OK) st = read_rows(r, cp, "control_points", 3, &n[0], &n[1], &P);
    if (st == CS_OK) st = csi_json_array(r, root, "weights", false, &wj);
    if (st == CS_OK && wj) st = read_rows(r, wj, "weights", 1, &n[0], &n[1], &W);
    for (int d = 0; d < 2 && st == CS_OK; ++d) {
        if (n[d] <= deg[d])
            st = csi_json_fail_key(r, "control_points", CS_ERR_INVALID, "has %lld control points along %s, but %s %lld "
                                   "needs at least %lld", (long long)n[d], d ? "v (rows)" : "u (per row)",
                                   dir_key[d][0], (long long)deg[d], (long long)deg[d] + 1);
        else
            st = read_knots(r, root, d, (int)deg[d], n[d], &t[d]);
    }
    cs_surface_def def = cs_surface_def_default();
    for (int d = 0; d < 2; ++d) def.degree[d] = (int)deg[d], def.ncontrol[d] = n[d], def.knots[d] = t[d];
    def.points = P, def.weights = W;
    if (st == CS_OK) st = check_def(r, &def);
    cs_surface *s = st == CS_OK ? cs_surface_create(&def, r->err) : NULL;
    cs_free(P), cs_free(W), cs_free(t[0]), cs_free(t[1]);
    return s;
}

static void *read_surface_doc(csi_json_reader *r, const json_t *root) { return read_surface(r, root); }

cs_surface *cs_surface_parse(const char *text, const char *source, cs_error *err)
{
    return csi_json_read_text(text, source, "<surface>", read_surface_doc, err);
}

cs_surface *cs_surface_load(const char *path, cs_error *err)
{
    return csi_json_read_path(path, "surface", read_surface_doc, err);
}

/* ---------------------------------------------------------------------------------- */
/* Writing */

char *cs_surface_format_text(const cs_surface *s, const char *name, const char *description, cs_error *err)
{
    if (!s) {
        cs_error_set(err, CS_ERR_INVALID, "surface writer: NULL surface");
        return NULL;
    }
    if (cs_surface_is_chart(s)) {
        cs_error_set(err, CS_ERR_INVALID, "surface writer: a mesh chart has no B-spline form");
        return NULL;
    }
    csi_text_buf b = {NULL, 0, 0, false};
    csi_text_put(&b, "{\n  \"format\": \"%s\",\n", CS_SURFACE_FORMAT);
    if (name) csi_text_put(&b, "  \"name\": "), csi_text_string(&b, name), csi_text_put(&b, ",\n");
    if (description) csi_text_put(&b, "  \"description\": "), csi_text_string(&b, description), csi_text_put(&b, ",\n");
    csi_text_put(&b, "  \"degree_u\": %d,\n  \"degree_v\": %d,\n", cs_surface_degree(s, 0), cs_surface_degree(s, 1));
    for (int d = 0; d < 2; ++d) {
        const double *t = cs_surface_knots(s, d);
        int64_t m = cs_surface_ncontrol(s, d) + cs_surface_degree(s, d) + 1;
        csi_text_put(&b, "  \"%s\": [", dir_key[d][1]);
        for (int64_t k = 0; k < m; ++k) csi_text_put(&b, "%s", k ? ", " : ""), csi_text_exact(&b, t[k]);
        csi_text_put(&b, "],\n");
    }
    int64_t nu = cs_surface_ncontrol(s, 0), nv = cs_surface_ncontrol(s, 1);
    const double *P = cs_surface_points(s), *W = cs_surface_weights(s);
    for (int part = 0; part < (W ? 2 : 1); ++part) {
        csi_text_put(&b, "%s  \"%s\": [\n", part ? ",\n" : "", part ? "weights" : "control_points");
        for (int64_t j = 0; j < nv; ++j) {
            csi_text_put(&b, "    [");
            for (int64_t i = 0; i < nu; ++i) {
                int64_t k = j * nu + i;
                csi_text_put(&b, "%s", i ? ", " : "");
                if (part) {
                    csi_text_exact(&b, W[k]);
                    continue;
                }
                csi_text_put(&b, "[");
                for (int c = 0; c < 3; ++c) csi_text_put(&b, "%s", c ? ", " : ""), csi_text_exact(&b, P[3 * k + c]);
                csi_text_put(&b, "]");
            }
            csi_text_put(&b, "]%s\n", j + 1 < nv ? "," : "");
        }
        csi_text_put(&b, "  ]");
    }
    csi_text_put(&b, "\n}\n");
    if (b.failed) {
        cs_free(b.s);
        cs_error_set(err, CS_ERR_NOMEM, "surface writer: out of memory");
        return NULL;
    }
    return b.s;
}

cs_status cs_surface_write(const cs_surface *s, const char *name, const char *description, const char *path,
                           cs_error *err)
{
    cs_error scratch; /* err may be NULL: the reader's check below reports its status in it */
    if (!err) err = &scratch;
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "surface writer: no path");
    char *text = cs_surface_format_text(s, name, description, err);
    if (!text) return err->status;
    cs_surface *back = cs_surface_parse(text, path, err);
    cs_status st = back ? cs_write_file_atomic(path, text, strlen(text), err) : err->status;
    cs_surface_destroy(&back);
    cs_free(text);
    return st;
}
