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
    cs_deployment_hold hold;
};

void cs_loads_file_destroy(cs_loads_file **f)
{
    if (!f || !*f) return;
    cs_loads_file *l = *f;
    cs_free(l->source), cs_free(l->joint), cs_free(l->vertex), cs_free(l->rod), cs_free(l->sliding);
    cs_free(l->supports);
    cs_free(l);
    *f = NULL;
}

/* Reader of entry k (an object with the list's keys) into f. */
typedef cs_status (*item_fn)(csi_json_reader *r, const json_t *v, cs_loads_file *f, int64_t k);

/* One list's entries for csi_json_each: objects with keys, each read by item into f. */
typedef struct items_ctx {
    const char *const *keys;
    cs_loads_file *f;
    item_fn item;
} items_ctx;

static cs_status read_item(csi_json_reader *r, const json_t *v, int64_t k, void *ctx)
{
    const items_ctx *c = ctx;
    cs_status st = csi_json_check_object(r, v, c->keys);
    return st == CS_OK ? c->item(r, v, c->f, k) : st;
}

/* The optional array root[key] of objects with the given keys: *n entries in a zeroed array *out of
 * records of that size, each read by item. */
static cs_status read_items(csi_json_reader *r, const json_t *root, const char *key, const char *const *keys,
                            size_t size, int64_t *n, void **out, cs_loads_file *f, item_fn item)
{
    const json_t *arr = NULL;
    *n = 0;
    cs_status st = csi_json_array(r, root, key, false, &arr);
    if (st != CS_OK || !arr || json_array_size(arr) == 0) return st;
    if (!(*out = cs_calloc(json_array_size(arr), size))) return csi_scn_nomem(r);
    *n = (int64_t)json_array_size(arr);
    items_ctx c = {keys, f, item};
    return csi_json_each(r, arr, key, read_item, &c);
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

/* The optional "force" and "couple" of a point load, at least one of them. */
static cs_status force_couple(csi_json_reader *r, const json_t *v, double force[3], double couple[3])
{
    cs_status st = csi_json_vector(r, v, "force", false, 3, force);
    if (st == CS_OK) st = csi_json_vector(r, v, "couple", false, 3, couple);
    if (st == CS_OK && !json_object_get(v, "force") && !json_object_get(v, "couple"))
        st = csi_json_fail(r, CS_ERR_PARSE, "give a 'force', a 'couple' or both");
    return st;
}

static cs_status joint_load(csi_json_reader *r, const json_t *v, cs_loads_file *f, int64_t k)
{
    cs_status st = csi_json_index(r, v, "joint", &f->joint[k].joint);
    return st == CS_OK ? force_couple(r, v, f->joint[k].force, f->joint[k].couple) : st;
}

static cs_status vertex_load(csi_json_reader *r, const json_t *v, cs_loads_file *f, int64_t k)
{
    cs_status st = csi_json_index(r, v, "segment", &f->vertex[k].segment);
    if (st == CS_OK) st = csi_json_index(r, v, "vertex", &f->vertex[k].vertex);
    return st == CS_OK ? force_couple(r, v, f->vertex[k].force, f->vertex[k].couple) : st;
}

static cs_status rod_load(csi_json_reader *r, const json_t *v, cs_loads_file *f, int64_t k)
{
    f->rod[k].rod = -1; /* every rod */
    cs_status st = json_object_get(v, "rod") ? csi_json_index(r, v, "rod", &f->rod[k].rod) : CS_OK;
    return st == CS_OK ? csi_json_vector(r, v, "load", true, 3, f->rod[k].load) : st;
}

static cs_status support(csi_json_reader *r, const json_t *v, cs_loads_file *f, int64_t k)
{
    static const char *const kinds[] = {"fixed", "pinned", "sliding", NULL};
    cs_linkage_support *s = &f->supports[k];
    int kind = 0;
    cs_status st = csi_json_index(r, v, "joint", &s->joint);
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
    }
    for (int64_t j = 0; j < k && st == CS_OK; ++j)
        if (f->supports[j].joint == s->joint)
            st = csi_json_fail_key(r, "joint", CS_ERR_INVALID, "joint %lld is already supported (supports[%lld])",
                                   (long long)s->joint, (long long)j);
    return st;
}

static cs_status read_lists(csi_json_reader *r, const json_t *root, cs_loads_file *f)
{
    static const char *const jk[] = {"joint", "force", "couple", NULL}, *const vk[] = {"segment", "vertex", "force", "couple", NULL},
                             *const rk[] = {"rod", "load", NULL}, *const sk[] = {"joint", "type", "normal", NULL};
    cs_status st = read_items(r, root, "joint_loads", jk, sizeof *f->joint, &f->loads.njoint, (void **)&f->joint, f,
                              joint_load);
    if (st == CS_OK)
        st = read_items(r, root, "vertex_loads", vk, sizeof *f->vertex, &f->loads.nvertex, (void **)&f->vertex, f,
                        vertex_load);
    if (st == CS_OK)
        st = read_items(r, root, "distributed_loads", rk, sizeof *f->rod, &f->loads.nrod, (void **)&f->rod, f, rod_load);
    /* every support may be sliding: room for each before they are read */
    const json_t *sup = json_object_get(root, "supports");
    size_t ns = json_is_array(sup) ? json_array_size(sup) : 0;
    if (st == CS_OK && ns > 0 && !(f->sliding = cs_calloc(ns, sizeof *f->sliding))) st = csi_scn_nomem(r);
    if (st == CS_OK)
        st = read_items(r, root, "supports", sk, sizeof *f->supports, &f->nsupports, (void **)&f->supports, f, support);
    f->loads.joint = f->joint, f->loads.vertex = f->vertex, f->loads.rod = f->rod, f->loads.sliding = f->sliding;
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
    if (st == CS_OK) st = read_lists(r, root, f);
    int hold = CS_HOLD_LOCKED;
    if (st == CS_OK && json_object_get(root, "deployment")) st = csi_scn_read_word(r, root, "deployment", holds, &hold);
    f->hold = (cs_deployment_hold)hold;
    if (st != CS_OK) cs_loads_file_destroy(&f);
    return f;
}

static void *read_loads_doc(csi_json_reader *r, const json_t *root) { return read_loads(r, root); }

cs_loads_file *cs_loads_file_parse(const char *text, const char *source, cs_error *err)
{
    return csi_json_read_text(text, source, "<loads>", read_loads_doc, err);
}

cs_loads_file *cs_loads_file_load(const char *path, cs_error *err)
{
    return csi_json_read_path(path, "loads", read_loads_doc, err);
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
        const double *m = f->vertex[k].couple;
        int64_t e = st == CS_OK && (m[0] != 0 || m[1] != 0 || m[2] != 0)
                        ? cs_linkage_vertex_couple_edge(lk, f->vertex[k].segment, f->vertex[k].vertex)
                        : -1;
        if (e >= 0)
            st = cs_error_set(err, CS_ERR_INVALID,
                              "%s: vertex_loads[%lld].couple: the edge %lld of vertex %lld of segment %lld is on a "
                              "joint edge or touches one (a couple needs free edges; at a joint: joint_loads)",
                              f->source, (long long)k, (long long)e, (long long)f->vertex[k].vertex,
                              (long long)f->vertex[k].segment);
    }
    for (int64_t k = 0; k < f->loads.nrod && st == CS_OK; ++k)
        st = f->rod[k].rod < 0 ? CS_OK : range(f, "distributed_loads", k, "rod", f->rod[k].rod, nr, "rods", err);
    for (int64_t k = 0; k < f->nsupports && st == CS_OK; ++k)
        st = range(f, "supports", k, "joint", f->supports[k].joint, nj, "joints", err);
    if (st == CS_OK && f->hold == CS_HOLD_TORQUE && cs_linkage_average_angle_index(lk) < 0)
        st = cs_error_set(err, CS_ERR_INVALID, "%s: deployment: 'torque' needs a linkage with actuated joints", f->source);
    return st;
}
