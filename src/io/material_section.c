/* Materials and cross-sections of the JSON input formats ("materials" and "sections" objects),
 * shared by the rod scenario (scenario.c) and the linkage format (linkage_format.c); see
 * io/material_section.h. Moved here unchanged from scenario.c. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/material_library.h"
#include "io/material_section.h"

cs_status csi_scn_nomem(csi_json_reader *r) { return csi_json_fail(r, CS_ERR_NOMEM, "out of memory"); }

/* "a, b or c" for messages listing the accepted words. */
static void scn_join(const char *const *words, char *out, size_t size)
{
    size_t used = 0;
    out[0] = '\0';
    for (const char *const *w = words; *w && used < size; ++w) {
        const char *sep = w == words ? "" : w[1] ? ", " : " or ";
        int n = snprintf(out + used, size - used, "%s'%s'", sep, *w);
        if (n > 0) used += (size_t)n;
    }
}

/* Index of word in the NULL-terminated list, or -1. */
static int scn_word(const char *const *words, const char *word)
{
    for (int k = 0; words[k]; ++k)
        if (strcmp(words[k], word) == 0) return k;
    return -1;
}

/* A string field that must be one of words; *out gets its index. */
cs_status csi_scn_read_word(csi_json_reader *r, const json_t *obj, const char *key,
                                  const char *const *words, int *out)
{
    const char *s = NULL;
    cs_status st = csi_json_string(r, obj, key, true, &s);
    if (st != CS_OK) return st;
    *out = scn_word(words, s);
    if (*out >= 0) return CS_OK;
    char list[160];
    scn_join(words, list, sizeof list);
    return csi_json_fail_key(r, key, CS_ERR_INVALID, "'%s' is not one of %s", s, list);
}

/* Position of name among n records of the given size whose first member is `char *name`. */
int64_t csi_scn_find_name(const void *records, size_t size, int64_t n, const char *name)
{
    for (int64_t i = 0; i < n; ++i) {
        const char *const *rec = (const void *)((const char *)records + (size_t)i * size);
        if (strcmp(*rec, name) == 0) return i;
    }
    return -1;
}

/* A field naming one of the records (materials or sections); *out gets the index. */
cs_status csi_scn_read_ref(csi_json_reader *r, const json_t *v, const void *records, size_t size,
                                 int64_t n, const char *what, int64_t *out)
{
    if (!json_is_string(v))
        return csi_json_fail(r, CS_ERR_PARSE, "expected a string (a %s name), got %s", what,
                          csi_json_type_name(v));
    *out = csi_scn_find_name(records, size, n, json_string_value(v));
    if (*out >= 0) return CS_OK;
    char list[200] = "";
    size_t used = 0;
    for (int64_t i = 0; i < n && used < sizeof list; ++i) {
        const char *const *rec = (const void *)((const char *)records + (size_t)i * size);
        int k = snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", *rec);
        if (k > 0) used += (size_t)k;
    }
    return csi_json_fail(r, CS_ERR_INVALID, "unknown %s '%s' (defined: %s)", what,
                      json_string_value(v), list);
}

static cs_status scn_read_shear(csi_json_reader *r, const json_t *v, csi_scn_material *m)
{
    bool has_nu = json_object_get(v, "nu") != NULL, has_g = json_object_get(v, "G") != NULL;
    if (has_nu == has_g)
        return csi_json_fail(r, CS_ERR_PARSE,
                          "give exactly one of 'nu' (Poisson's ratio) and 'G' "
                          "(shear modulus)");
    if (has_g) return csi_json_positive(r, v, "G", true, &m->G);
    double nu = 0;
    cs_status st = csi_json_number(r, v, "nu", true, &nu);
    if (st != CS_OK) return st;
    if (!(nu > -1 && nu < 0.5))
        return csi_json_fail_key(r, "nu", CS_ERR_INVALID, "%g is outside (-1, 0.5)", nu);
    m->G = m->E / (2 * (1 + nu));
    return CS_OK;
}

/* {"name": "PETG", ...}: the library material's values, each of which the other keys may override. */
static cs_status scn_read_library_material(csi_json_reader *r, const json_t *v, csi_scn_material *m)
{
    const char *lib = NULL;
    cs_status st = csi_json_string(r, v, "name", true, &lib);
    if (st != CS_OK) return st;
    const cs_library_material *L = cs_material_library_find(lib);
    if (!L) {
        char list[200] = "";
        size_t used = 0;
        for (int64_t i = 0; i < cs_material_library_count() && used < sizeof list; ++i) {
            int k = snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", cs_material_library_get(i)->name);
            if (k > 0) used += (size_t)k;
        }
        return csi_json_fail_key(r, "name", CS_ERR_INVALID, "unknown library material '%s' (known: %s)", lib, list);
    }
    m->E = L->E, m->G = L->E / (2 * (1 + L->nu)), m->density = L->density, m->yield_stress = L->yield_stress;
    st = csi_json_positive(r, v, "E", false, &m->E);
    bool shear = json_object_get(v, "nu") || json_object_get(v, "G");
    if (st == CS_OK && shear) st = scn_read_shear(r, v, m);
    else if (st == CS_OK) m->G = m->E / (2 * (1 + L->nu));
    return st;
}

cs_status csi_scn_read_material(csi_json_reader *r, const char *name, const json_t *v, void *rec)
{
    csi_scn_material *m = rec;
    static const char *const keys[] = {"name", "E", "nu", "G", "density", "yield_stress", NULL};
    m->name = cs_strdup(name);
    if (!m->name) return csi_scn_nomem(r);
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK && json_object_get(v, "name")) st = scn_read_library_material(r, v, m);
    else {
        if (st == CS_OK) st = csi_json_positive(r, v, "E", true, &m->E);
        if (st == CS_OK) st = scn_read_shear(r, v, m);
    }
    if (st == CS_OK) st = csi_json_positive(r, v, "density", false, &m->density);
    /* for the stress constraint of design optimization (thesis §3.5) and the utilization of
     * cshell analyze; records are zeroed */
    if (st == CS_OK) st = csi_json_positive(r, v, "yield_stress", false, &m->yield_stress);
    return st;
}

/* The section types of the file and the keys each accepts. */
typedef struct scn_section_type {
    const char *name;
    cs_section_kind kind;
    const char *const *keys;
} scn_section_type;

static const char *const box_keys[] = {"type", "width", "height", "mesh_size", NULL};
static const char *const l_keys[] = {"type", "width", "height", "thickness", "mesh_size", NULL};
static const char *const polygon_keys[] = {"type", "points", "mesh_size", NULL};
static const char *const section_type_names[] = {"rectangle", "ellipse", "L", "polygon", NULL};
static const scn_section_type section_types[] = {
    {"rectangle", CS_SECTION_RECTANGLE, box_keys},
    {"ellipse", CS_SECTION_ELLIPSE, box_keys},
    {"L", CS_SECTION_L, l_keys},
    {"polygon", CS_SECTION_POLYGON, polygon_keys},
};

/* Fill a section definition from the fields of its type; polygon points go to *poly. */
static cs_status scn_read_section_def(csi_json_reader *r, const json_t *v, cs_section_def *def,
                                         double **poly)
{
    int type = 0;
    cs_status st = csi_json_check_object(r, v, NULL);
    if (st == CS_OK) st = csi_scn_read_word(r, v, "type", section_type_names, &type);
    if (st != CS_OK) return st;
    const scn_section_type *t = &section_types[type];
    def->kind = t->kind;
    st = csi_json_check_object(r, v, t->keys);
    if (st == CS_OK && t->kind != CS_SECTION_POLYGON) {
        st = csi_json_positive(r, v, "width", true, &def->width);
        if (st == CS_OK) st = csi_json_positive(r, v, "height", true, &def->height);
    }
    if (st == CS_OK && t->kind == CS_SECTION_L)
        st = csi_json_positive(r, v, "thickness", true, &def->thickness);
    if (st == CS_OK && t->kind == CS_SECTION_POLYGON) {
        const json_t *pts = NULL;
        int64_t n = 0;
        st = csi_json_array(r, v, "points", true, &pts);
        size_t mark = csi_json_push_key(r, "points");
        if (st == CS_OK) st = csi_json_as_points(r, pts, 2, 3, poly, &n);
        csi_json_pop(r, mark);
        def->polygon = *poly;
        def->polygon_count = (int)n;
    }
    if (st == CS_OK) st = csi_json_positive(r, v, "mesh_size", false, &def->mesh_size);
    return st;
}

cs_status csi_scn_read_section(csi_json_reader *r, const char *name, const json_t *v, void *rec)
{
    csi_scn_section *sec = rec;
    sec->name = cs_strdup(name);
    if (!sec->name) return csi_scn_nomem(r);
    cs_section_def def = cs_section_def_default();
    double *poly = NULL;
    cs_status st = scn_read_section_def(r, v, &def, &poly);
    if (st == CS_OK) {
        cs_error e;
        cs_error_clear(&e);
        sec->section = cs_section_create(&def, &e);
        if (!sec->section)
            st = csi_json_fail(r, e.status ? e.status : CS_ERR_INVALID, "%s", e.message);
    }
    cs_free(poly);
    return st;
}

/* Read a non-empty object of named records with one reader per entry (records of the given
 * size, whose first member is `char *name`, allocated into *out). */

cs_status csi_scn_read_named(csi_json_reader *r, const json_t *root, const char *key, size_t size,
                                   csi_scn_entry_fn read, void **out, int64_t *count)
{
    const json_t *obj = NULL;
    cs_status st = csi_json_object(r, root, key, true, &obj);
    if (st != CS_OK) return st;
    size_t n = json_object_size(obj);
    if (n == 0) return csi_json_fail_key(r, key, CS_ERR_INVALID, "must define at least one entry");
    char *recs = cs_calloc(n, size);
    if (!recs) return csi_scn_nomem(r);
    *out = recs;
    *count = 0;
    size_t mark = csi_json_push_key(r, key);
    const char *name;
    json_t *v;
    json_object_foreach ((json_t *)obj, name, v) {
        size_t inner = csi_json_push_key(r, name);
        st = read(r, name, v, recs + (size_t)*count * size);
        ++*count; /* counted even on failure, so destroy frees what was allocated */
        csi_json_pop(r, inner);
        if (st != CS_OK) break;
    }
    csi_json_pop(r, mark);
    return st;
}

/* Edge properties from the material and the edge's section (cs_rod_edge_props_from_section). */
cs_rod_edge_props csi_scn_edge_props(const csi_scn_material *m, const cs_section *sec)
{
    return cs_rod_edge_props_from_section(cs_section_properties(sec), m->E, m->G, m->density);
}

void csi_scn_section_extent(const cs_section *sec, double extent[2])
{
    const double *uv = NULL;
    int nv = cs_section_outline(sec, &uv);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int i = 0; i < nv; ++i)
        for (int c = 0; c < 2; ++c) lo[c] = fmin(lo[c], uv[2 * i + c]), hi[c] = fmax(hi[c], uv[2 * i + c]);
    for (int c = 0; c < 2; ++c) extent[c] = hi[c] - lo[c];
}
