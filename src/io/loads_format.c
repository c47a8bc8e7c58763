/* "cshell.loads/1" files (design note in cshell/loads_format.h; the format: docs/formats.md). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/loads_format.h"
#include "io/json_read.h"
#include "io/material_section.h"

struct cs_loads_file {
    char *source;
    cs_linkage_loads loads;
    cs_linkage_joint_load *joint;
    cs_linkage_vertex_load *vertex;
    cs_linkage_rod_load *rod;
    cs_linkage_sliding *sliding;
    cs_linkage_support *supports;
    int64_t nsupports;
    int64_t *sliding_support; /* nsliding: the support entry of each sliding plane */
    cs_deployment_hold hold;
};

void cs_loads_file_destroy(cs_loads_file **f)
{
    if (!f || !*f) return;
    cs_loads_file *l = *f;
    cs_free(l->source), cs_free(l->joint), cs_free(l->vertex), cs_free(l->rod), cs_free(l->sliding);
    cs_free(l->supports), cs_free(l->sliding_support);
    cs_free(l);
    *f = NULL;
}

/* root[key]: an optional array; *n its length and *out a zeroed array of that many records. */
static cs_status read_list(csi_json_reader *r, const json_t *root, const char *key, size_t size, const json_t **arr,
                           int64_t *n, void **out)
{
    *arr = NULL, *n = 0;
    cs_status st = csi_json_array(r, root, key, false, arr);
    if (st != CS_OK || !*arr || json_array_size(*arr) == 0) return st;
    *n = (int64_t)json_array_size(*arr);
    if (!(*out = cs_calloc((size_t)*n, size))) return csi_scn_nomem(r);
    return CS_OK;
}

/* An index >= 0 (its upper bound comes from the linkage, cs_loads_file_check). */
static cs_status read_index(csi_json_reader *r, const json_t *v, const char *key, int64_t *out)
{
    cs_status st = csi_json_integer(r, v, key, true, -INT64_MAX / 16, INT64_MAX / 16, out);
    if (st == CS_OK && *out < 0) st = csi_json_fail_key(r, key, CS_ERR_INVALID, "%lld is not an index (>= 0)", (long long)*out);
    return st;
}

static cs_status read_self_weight(csi_json_reader *r, const json_t *root, cs_loads_file *f)
{
    const json_t *sw = NULL;
    cs_status st = csi_json_object(r, root, "self_weight", false, &sw);
    if (st != CS_OK || !sw) return st;
    static const char *const keys[] = {"g", "direction", NULL};
    size_t mark = csi_json_push_key(r, "self_weight");
    double g = 9.81, dir[3] = {0, 0, -1};
    st = csi_json_check_object(r, sw, keys);
    if (st == CS_OK) st = csi_json_positive(r, sw, "g", false, &g);
    if (st == CS_OK) st = csi_json_vector(r, sw, "direction", false, 3, dir);
    double n = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    if (st == CS_OK && !(n > 0 && isfinite(n)))
        st = csi_json_fail_key(r, "direction", CS_ERR_INVALID, "must be a non-zero vector");
    for (int c = 0; c < 3 && st == CS_OK; ++c) f->loads.gravity[c] = g * dir[c] / n;
    if (st == CS_OK && !cs_all_finite(f->loads.gravity, 3))
        st = csi_json_fail_key(r, "g", CS_ERR_INVALID, "g times the direction is not finite");
    csi_json_pop(r, mark);
    return st;
}

static cs_status read_joint_loads(csi_json_reader *r, const json_t *root, cs_loads_file *f)
{
    const json_t *a;
    cs_status st = read_list(r, root, "joint_loads", sizeof *f->joint, &a, &f->loads.njoint, (void **)&f->joint);
    static const char *const keys[] = {"joint", "force", "couple", NULL};
    size_t mark = csi_json_push_key(r, "joint_loads");
    for (int64_t k = 0; k < f->loads.njoint && st == CS_OK; ++k) {
        const json_t *v = json_array_get(a, (size_t)k);
        size_t m = csi_json_push_index(r, (size_t)k);
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK) st = read_index(r, v, "joint", &f->joint[k].joint);
        if (st == CS_OK) st = csi_json_vector(r, v, "force", false, 3, f->joint[k].force);
        if (st == CS_OK) st = csi_json_vector(r, v, "couple", false, 3, f->joint[k].couple);
        if (st == CS_OK && !json_object_get(v, "force") && !json_object_get(v, "couple"))
            st = csi_json_fail(r, CS_ERR_PARSE, "give a 'force', a 'couple' or both");
        csi_json_pop(r, m);
    }
    csi_json_pop(r, mark);
    f->loads.joint = f->joint;
    return st;
}

static cs_status read_vertex_loads(csi_json_reader *r, const json_t *root, cs_loads_file *f)
{
    const json_t *a;
    cs_status st = read_list(r, root, "vertex_loads", sizeof *f->vertex, &a, &f->loads.nvertex, (void **)&f->vertex);
    static const char *const keys[] = {"segment", "vertex", "force", NULL};
    size_t mark = csi_json_push_key(r, "vertex_loads");
    for (int64_t k = 0; k < f->loads.nvertex && st == CS_OK; ++k) {
        const json_t *v = json_array_get(a, (size_t)k);
        size_t m = csi_json_push_index(r, (size_t)k);
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK) st = read_index(r, v, "segment", &f->vertex[k].segment);
        if (st == CS_OK) st = read_index(r, v, "vertex", &f->vertex[k].vertex);
        if (st == CS_OK) st = csi_json_vector(r, v, "force", true, 3, f->vertex[k].force);
        csi_json_pop(r, m);
    }
    csi_json_pop(r, mark);
    f->loads.vertex = f->vertex;
    return st;
}

static cs_status read_distributed(csi_json_reader *r, const json_t *root, cs_loads_file *f)
{
    const json_t *a;
    cs_status st = read_list(r, root, "distributed_loads", sizeof *f->rod, &a, &f->loads.nrod, (void **)&f->rod);
    static const char *const keys[] = {"rod", "load", NULL};
    size_t mark = csi_json_push_key(r, "distributed_loads");
    for (int64_t k = 0; k < f->loads.nrod && st == CS_OK; ++k) {
        const json_t *v = json_array_get(a, (size_t)k);
        size_t m = csi_json_push_index(r, (size_t)k);
        f->rod[k].rod = -1; /* every rod */
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK && json_object_get(v, "rod")) st = read_index(r, v, "rod", &f->rod[k].rod);
        if (st == CS_OK) st = csi_json_vector(r, v, "load", true, 3, f->rod[k].load);
        csi_json_pop(r, m);
    }
    csi_json_pop(r, mark);
    f->loads.rod = f->rod;
    return st;
}

static cs_status read_supports(csi_json_reader *r, const json_t *root, cs_loads_file *f)
{
    const json_t *a;
    cs_status st = read_list(r, root, "supports", sizeof *f->supports, &a, &f->nsupports, (void **)&f->supports);
    if (st == CS_OK && f->nsupports > 0) {
        f->sliding = cs_calloc((size_t)f->nsupports, sizeof *f->sliding);
        f->sliding_support = cs_calloc((size_t)f->nsupports, sizeof *f->sliding_support);
        if (!f->sliding || !f->sliding_support) st = csi_scn_nomem(r);
    }
    static const char *const keys[] = {"joint", "type", "normal", NULL};
    static const char *const kinds[] = {"fixed", "pinned", "sliding", NULL};
    size_t mark = csi_json_push_key(r, "supports");
    for (int64_t k = 0; k < f->nsupports && st == CS_OK; ++k) {
        const json_t *v = json_array_get(a, (size_t)k);
        cs_linkage_support *s = &f->supports[k];
        size_t m = csi_json_push_index(r, (size_t)k);
        int kind = 0;
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK) st = read_index(r, v, "joint", &s->joint);
        if (st == CS_OK) st = csi_scn_read_word(r, v, "type", kinds, &kind);
        s->kind = (cs_support_kind)kind;
        bool has_normal = json_object_get(v, "normal") != NULL;
        if (st == CS_OK && has_normal != (s->kind == CS_SUPPORT_SLIDING))
            st = csi_json_fail(r, CS_ERR_PARSE, "a 'normal' is required for type 'sliding' and only there");
        if (st == CS_OK && has_normal) st = csi_json_vector(r, v, "normal", true, 3, s->normal);
        if (st == CS_OK && has_normal && !(fabs(s->normal[0]) + fabs(s->normal[1]) + fabs(s->normal[2]) > 0))
            st = csi_json_fail_key(r, "normal", CS_ERR_INVALID, "must be a non-zero vector");
        if (st == CS_OK && has_normal) {
            int64_t i = f->loads.nsliding++;
            f->sliding[i].joint = s->joint;
            memcpy(f->sliding[i].normal, s->normal, sizeof s->normal);
            f->sliding_support[i] = k;
        }
        for (int64_t j = 0; j < k && st == CS_OK; ++j)
            if (f->supports[j].joint == s->joint)
                st = csi_json_fail_key(r, "joint", CS_ERR_INVALID, "joint %lld is already supported (supports[%lld])",
                                       (long long)s->joint, (long long)j);
        csi_json_pop(r, m);
    }
    csi_json_pop(r, mark);
    f->loads.sliding = f->sliding;
    return st;
}

static cs_loads_file *read_loads(csi_json_reader *r, const json_t *root)
{
    static const char *const keys[] = {"format", "name", "description", "self_weight", "joint_loads",
                                       "vertex_loads", "distributed_loads", "supports", "deployment", NULL};
    static const char *const holds[] = {"locked", "torque", NULL};
    cs_loads_file *f = cs_calloc(1, sizeof *f);
    if (!f) {
        csi_scn_nomem(r);
        return NULL;
    }
    f->loads = cs_linkage_loads_default();
    const char *format = NULL, *text = NULL;
    cs_status st = (f->source = cs_strdup(r->source)) ? csi_json_check_object(r, root, NULL) : csi_scn_nomem(r);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_LOADS_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                               CS_LOADS_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_string(r, root, "name", false, &text);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &text);
    if (st == CS_OK) st = read_self_weight(r, root, f);
    if (st == CS_OK) st = read_joint_loads(r, root, f);
    if (st == CS_OK) st = read_vertex_loads(r, root, f);
    if (st == CS_OK) st = read_distributed(r, root, f);
    if (st == CS_OK) st = read_supports(r, root, f);
    int hold = CS_HOLD_LOCKED;
    if (st == CS_OK && json_object_get(root, "deployment")) st = csi_scn_read_word(r, root, "deployment", holds, &hold);
    f->hold = (cs_deployment_hold)hold;
    if (st != CS_OK) cs_loads_file_destroy(&f);
    return f;
}

cs_loads_file *cs_loads_file_parse(const char *text, const char *source, cs_error *err)
{
    const char *src = source ? source : "<loads>";
    if (!text) {
        cs_error_set(err, CS_ERR_INVALID, "%s: text is NULL", src);
        return NULL;
    }
    csi_json_use_allocator();
    csi_json_reader r;
    csi_json_init(&r, src, err);
    json_t *root = csi_json_parse(&r, text);
    if (!root) return NULL;
    cs_loads_file *f = read_loads(&r, root);
    json_decref(root);
    return f;
}

cs_loads_file *cs_loads_file_load(const char *path, cs_error *err)
{
    if (!path) {
        cs_error_set(err, CS_ERR_INVALID, "loads: path is NULL");
        return NULL;
    }
    char *text = cs_read_file(path, NULL, err);
    if (!text) return NULL;
    cs_loads_file *f = cs_loads_file_parse(text, path, err);
    cs_free(text);
    return f;
}

const cs_linkage_loads *cs_loads_file_loads(const cs_loads_file *f) { return &f->loads; }

const cs_linkage_support *cs_loads_file_supports(const cs_loads_file *f, int64_t *n)
{
    *n = f->nsupports;
    return f->supports;
}

cs_deployment_hold cs_loads_file_hold(const cs_loads_file *f) { return f->hold; }

/* "<file>: <list>[k].<key>: <value> is out of range (<n> <what>)" when value >= n. */
static cs_status range(const cs_loads_file *f, const char *list, int64_t k, const char *key, int64_t value, int64_t n,
                       const char *what, cs_error *err)
{
    if (value < n) return CS_OK;
    return cs_error_set(err, CS_ERR_INVALID, "%s: %s[%lld].%s: %lld is out of range (the linkage has %lld %s)",
                        f->source, list, (long long)k, key, (long long)value, (long long)n, what);
}

cs_status cs_loads_file_check(const cs_loads_file *f, const cs_linkage *lk, cs_error *err)
{
    if (!f || !lk) return cs_error_set(err, CS_ERR_INVALID, "loads check: NULL argument");
    int64_t nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk), nr = cs_linkage_nrods(lk);
    cs_status st = CS_OK;
    for (int64_t k = 0; k < f->loads.njoint && st == CS_OK; ++k)
        st = range(f, "joint_loads", k, "joint", f->joint[k].joint, nj, "joints", err);
    for (int64_t k = 0; k < f->loads.nvertex && st == CS_OK; ++k) {
        st = range(f, "vertex_loads", k, "segment", f->vertex[k].segment, ns, "segments", err);
        if (st == CS_OK)
            st = range(f, "vertex_loads", k, "vertex", f->vertex[k].vertex,
                       cs_rod_nvertices(cs_linkage_segment_rod(lk, f->vertex[k].segment)), "vertices in that segment",
                       err);
    }
    for (int64_t k = 0; k < f->loads.nrod && st == CS_OK; ++k)
        st = f->rod[k].rod < 0 ? CS_OK : range(f, "distributed_loads", k, "rod", f->rod[k].rod, nr, "rods", err);
    for (int64_t k = 0; k < f->nsupports && st == CS_OK; ++k)
        st = range(f, "supports", k, "joint", f->supports[k].joint, nj, "joints", err);
    if (st == CS_OK && f->hold == CS_HOLD_TORQUE && cs_linkage_average_angle_index(lk) < 0)
        st = cs_error_set(err, CS_ERR_INVALID, "%s: deployment: 'torque' needs a linkage with actuated joints", f->source);
    return st;
}
