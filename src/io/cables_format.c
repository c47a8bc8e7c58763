/* Cables in files (design note in cshell/cables_format.h; the format: docs/formats.md "Cables"). */
#include <math.h>
#include <string.h>

#include "cshell/cables_format.h"
#include "io/cables_format.h"
#include "io/material_section.h"

struct cs_cables_file {
    char *source;
    int64_t n;
    cs_linkage_cable_def *cables;
};

/* One END value v (at the reader's current key): a joint index, {"segment", "vertex"} or {"anchor"}. */
static cs_status read_end_value(csi_json_reader *r, const json_t *v, cs_cable_end *e)
{
    memset(e, 0, sizeof *e);
    cs_status st = CS_OK;
    if (json_is_integer(v)) {
        e->kind = CS_CABLE_JOINT, e->joint = (int64_t)json_integer_value(v);
        if (e->joint < 0) st = csi_json_fail(r, CS_ERR_INVALID, "%lld is not a joint index (>= 0)", (long long)e->joint);
    } else if (json_is_object(v) && json_object_get(v, "anchor")) {
        static const char *const keys[] = {"anchor", NULL};
        e->kind = CS_CABLE_ANCHOR;
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK) st = csi_json_vector(r, v, "anchor", true, 3, e->point);
    } else if (json_is_object(v)) {
        static const char *const keys[] = {"segment", "vertex", NULL};
        e->kind = CS_CABLE_VERTEX;
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK) st = csi_json_index(r, v, "segment", &e->segment);
        if (st == CS_OK) st = csi_json_index(r, v, "vertex", &e->vertex);
    } else {
        st = csi_json_fail(r, CS_ERR_PARSE, "expected a joint index, {\"segment\": s, \"vertex\": v} or "
                           "{\"anchor\": [x, y, z]}, got %s", csi_json_type_name(v));
    }
    return st;
}

/* obj[key], required. */
static cs_status read_end(csi_json_reader *r, const json_t *obj, const char *key, cs_cable_end *e)
{
    const json_t *v = json_object_get(obj, key);
    if (!v) return csi_json_fail_key(r, key, CS_ERR_PARSE, "required field is missing");
    size_t mark = csi_json_push_key(r, key);
    cs_status st = read_end_value(r, v, e);
    csi_json_pop(r, mark);
    return st;
}

/* obj["via"] (optional): joints or rod vertices, into via (room counted by the caller). */
static cs_status read_via(csi_json_reader *r, const json_t *obj, cs_cable_end *via, cs_linkage_cable_def *c)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, obj, "via", false, &arr);
    if (st != CS_OK || !arr) return st;
    size_t mark = csi_json_push_key(r, "via");
    for (size_t k = 0; k < json_array_size(arr) && st == CS_OK; ++k) {
        size_t inner = csi_json_push_index(r, k);
        st = read_end_value(r, json_array_get(arr, k), &via[k]);
        if (st == CS_OK && via[k].kind == CS_CABLE_ANCHOR)
            st = csi_json_fail(r, CS_ERR_INVALID, "a via point must be a joint or a rod vertex, not an anchor");
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    if (st == CS_OK) c->nvia = (int64_t)json_array_size(arr), c->via = arr && c->nvia > 0 ? via : NULL;
    return st;
}

static cs_status read_cable(csi_json_reader *r, const json_t *v, cs_cable_end *via, cs_linkage_cable_def *c)
{
    static const char *const keys[] = {"from", "via", "to", "stiffness", "rest_length", NULL};
    *c = cs_linkage_cable_def_default();
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = read_end(r, v, "from", &c->from);
    if (st == CS_OK) st = read_via(r, v, via, c);
    if (st == CS_OK) st = read_end(r, v, "to", &c->to);
    if (st == CS_OK && c->nvia == 0 && c->from.kind == CS_CABLE_ANCHOR && c->to.kind == CS_CABLE_ANCHOR)
        st = csi_json_fail(r, CS_ERR_INVALID, "both ends are anchors (one must be on the linkage)");
    if (st == CS_OK) st = csi_json_positive(r, v, "stiffness", true, &c->stiffness);
    if (st == CS_OK) st = csi_json_positive(r, v, "rest_length", false, &c->rest_length);
    return st;
}

cs_status csi_cables_read(csi_json_reader *r, const json_t *root, cs_linkage_cable_def **out, int64_t *n)
{
    const json_t *arr = NULL;
    *out = NULL, *n = 0;
    cs_status st = csi_json_array(r, root, "cables", false, &arr);
    if (st != CS_OK || !arr || json_array_size(arr) == 0) return st;
    size_t m = json_array_size(arr), nvia = 0;
    for (size_t k = 0; k < m; ++k) {
        const json_t *via = json_object_get(json_array_get(arr, k), "via");
        nvia += json_is_array(via) ? json_array_size(via) : 0;
    }
    /* the via points after the cables, in the same block: one cs_free releases both */
    if (!(*out = cs_calloc(1, sizeof **out * m + sizeof(cs_cable_end) * nvia))) return csi_scn_nomem(r);
    cs_cable_end *via = (cs_cable_end *)(void *)(*out + m);
    size_t mark = csi_json_push_key(r, "cables");
    for (size_t k = 0; k < m && st == CS_OK; ++k) {
        size_t inner = csi_json_push_index(r, k);
        st = read_cable(r, json_array_get(arr, k), via, &(*out)[k]);
        via += (*out)[k].nvia;
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    if (st != CS_OK) {
        cs_free(*out);
        *out = NULL;
        return st;
    }
    *n = (int64_t)m;
    return CS_OK;
}

static json_t *end_json(const cs_cable_end *e)
{
    switch (e->kind) {
    case CS_CABLE_JOINT: return json_integer(e->joint);
    case CS_CABLE_VERTEX: return json_pack("{s:I,s:I}", "segment", (json_int_t)e->segment, "vertex", (json_int_t)e->vertex);
    case CS_CABLE_ANCHOR: return json_pack("{s:[f,f,f]}", "anchor", e->point[0], e->point[1], e->point[2]);
    }
    return json_null();
}

json_t *csi_cables_json(const cs_linkage *lk)
{
    int64_t n = cs_linkage_ncables(lk);
    if (n == 0) return NULL;
    cs_linkage_cable_def *c = cs_malloc(sizeof *c * (size_t)n);
    double *L = cs_malloc(sizeof(double) * (size_t)n);
    json_t *arr = c && L ? json_array() : NULL;
    if (arr) {
        cs_linkage_cables_get(lk, n, c);
        cs_linkage_cable_rest_lengths(lk, L);
        for (int64_t k = 0; k < n; ++k) {
            json_t *one = json_pack("{s:o}", "from", end_json(&c[k].from));
            if (c[k].nvia > 0) {
                json_t *via = json_array();
                for (int64_t v = 0; v < c[k].nvia; ++v) json_array_append_new(via, end_json(&c[k].via[v]));
                json_object_set_new(one, "via", via);
            }
            json_object_set_new(one, "to", end_json(&c[k].to));
            json_object_set_new(one, "stiffness", json_real(c[k].stiffness));
            json_object_set_new(one, "rest_length", json_real(L[k]));
            json_array_append_new(arr, one);
        }
    }
    cs_free(c), cs_free(L);
    return arr;
}

cs_status csi_cables_apply(const char *source, int64_t n, const cs_linkage_cable_def *c, cs_linkage *lk, cs_error *err)
{
    cs_error e;
    cs_status st = cs_linkage_set_cables(lk, n, c, &e);
    if (st != CS_OK) cs_error_set(err, st, "%s: cables: %s", source, e.message);
    return st;
}

void cs_cables_file_destroy(cs_cables_file **f)
{
    if (!f || !*f) return;
    cs_free((*f)->source), cs_free((*f)->cables);
    cs_free(*f);
    *f = NULL;
}

static void *read_doc(csi_json_reader *r, const json_t *root)
{
    static const char *const keys[] = {"format", "name", "description", "cables", NULL};
    cs_cables_file *f = cs_calloc(1, sizeof *f);
    if (!f) {
        csi_scn_nomem(r);
        return NULL;
    }
    const char *format = NULL, *text = NULL;
    cs_status st = (f->source = cs_strdup(r->source)) ? csi_json_check_object(r, root, NULL) : csi_scn_nomem(r);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_CABLES_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                               CS_CABLES_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_string(r, root, "name", false, &text);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &text);
    if (st == CS_OK) st = csi_cables_read(r, root, &f->cables, &f->n);
    if (st == CS_OK && f->n == 0) st = csi_json_fail_key(r, "cables", CS_ERR_INVALID, "must list at least one cable");
    if (st != CS_OK) cs_cables_file_destroy(&f);
    return f;
}

cs_cables_file *cs_cables_file_parse(const char *text, const char *source, cs_error *err)
{
    return csi_json_read_text(text, source, "<cables>", read_doc, err);
}

cs_cables_file *cs_cables_file_load(const char *path, cs_error *err)
{
    return csi_json_read_path(path, "cables", read_doc, err);
}

const cs_linkage_cable_def *cs_cables_file_cables(const cs_cables_file *f, int64_t *n)
{
    *n = f->n;
    return f->cables;
}

cs_status cs_cables_file_apply(const cs_cables_file *f, cs_linkage *lk, cs_error *err)
{
    return csi_cables_apply(f->source, f->n, f->cables, lk, err);
}
