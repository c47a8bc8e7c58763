/* "cshell.kit/1" files (design note in cshell/kit_format.h; the format: docs/formats.md "Kit"). */
#include <math.h>
#include <string.h>

#include "cshell/kit_format.h"
#include "io/json_read.h"
#include "io/material_section.h"

struct cs_kit_file {
    double length_scale;
    int64_t nparts[CS_KIT_NKINDS];
    double *values;                 /* every kind's parts, linear first (m and rad) */
    double *parts[CS_KIT_NKINDS];   /* into values */
    double *written[CS_KIT_NKINDS]; /* the same as the file gives them (angles in degrees), after values */
    int64_t *counts[CS_KIT_NKINDS]; /* one allocation, counts[0] owns it */
    int64_t ndesigns;
    const char *structure; /* the designs' family: "cshell" or "orthogonal" (static), NULL without designs */
};

void cs_kit_file_destroy(cs_kit_file **f)
{
    if (!f || !*f) return;
    cs_free((*f)->values), cs_free((*f)->counts[0]);
    cs_free(*f);
    *f = NULL;
}

static const char *const part_keys[] = {"linear_parts", "end_parts", "angular_parts_deg"};

/* What the entry readers fill (csi_json_each): the file, the kind of the part list being read, and
 * for the designs the uses of every part. */
typedef struct kit_read {
    cs_kit_file *f;
    int kind;
    int64_t *uses[CS_KIT_NKINDS];
} kit_read;

/* Sizes of the three part lists (each a required array) into f->nparts, and room for them. */
static cs_status size_parts(csi_json_reader *r, const json_t *root, cs_kit_file *f, const json_t *lists[])
{
    int64_t nval = 0, npart = 0;
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        cs_status st = csi_json_array(r, root, part_keys[k], true, &lists[k]);
        if (st != CS_OK) return st;
        f->nparts[k] = (int64_t)json_array_size(lists[k]);
        nval += f->nparts[k] * cs_kit_kind_size((cs_kit_kind)k), npart += f->nparts[k];
    }
    f->values = cs_calloc(2 * (size_t)nval + 1, sizeof(double));
    f->counts[0] = cs_calloc((size_t)npart + 1, sizeof(int64_t));
    if (!f->values || !f->counts[0]) return csi_scn_nomem(r);
    f->parts[0] = f->values, f->written[0] = f->values + nval;
    for (int k = 1; k < CS_KIT_NKINDS; ++k) {
        int64_t n = f->nparts[k - 1] * cs_kit_kind_size((cs_kit_kind)(k - 1));
        f->parts[k] = f->parts[k - 1] + n, f->written[k] = f->written[k - 1] + n;
        f->counts[k] = f->counts[k - 1] + f->nparts[k - 1];
    }
    return CS_OK;
}

/* Part i of kind c->kind: {"count", "values"} with the values checked for the kind. */
static cs_status read_part(csi_json_reader *r, const json_t *v, int64_t i, void *ctx)
{
    static const char *const keys[] = {"count", "values", NULL};
    cs_kit_file *f = ((kit_read *)ctx)->f;
    int k = ((kit_read *)ctx)->kind;
    int d = cs_kit_kind_size((cs_kit_kind)k);
    double *p = f->parts[k] + d * i;
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_integer(r, v, "count", false, 0, INT64_MAX / 4, &f->counts[k][i]);
    if (st == CS_OK) st = csi_json_vector(r, v, "values", true, d, p);
    if (st != CS_OK) return st;
    memcpy(f->written[k] + d * i, p, sizeof(double) * (size_t)d);
    if (k == CS_KIT_ANGULAR) {
        if (!(p[0] >= 0 && p[0] <= 180))
            return csi_json_fail_key(r, "values", CS_ERR_INVALID, "%g is not an unsigned angle in [0, 180] degrees",
                                     p[0]);
        p[0] *= CS_PI / 180;
        return CS_OK;
    }
    for (int a = 0; a < d; ++a)
        if (!(p[a] > 0)) return csi_json_fail_key(r, "values", CS_ERR_INVALID, "length %g is not positive", p[a]);
    if (d == 2 && p[0] > p[1])
        return csi_json_fail_key(r, "values", CS_ERR_INVALID, "the shorter length comes first (%g > %g)", p[0],
                                 p[1]);
    return CS_OK;
}

static cs_status read_parts(csi_json_reader *r, const json_t *root, cs_kit_file *f)
{
    const json_t *lists[CS_KIT_NKINDS];
    cs_status st = size_parts(r, root, f, lists);
    kit_read c = {f, 0, {NULL, NULL, NULL}};
    for (c.kind = 0; c.kind < CS_KIT_NKINDS && st == CS_OK; ++c.kind)
        st = csi_json_each(r, lists[c.kind], part_keys[c.kind], read_part, &c);
    return st;
}

/* Element j of a design: its kind, place and part (counted into c->uses). */
static cs_status read_element(csi_json_reader *r, const json_t *e, int64_t j, void *ctx)
{
    (void)j;
    const kit_read *c = ctx;
    const cs_kit_file *f = c->f;
    static const char *const keys[] = {"kind", "rod", "joint", "segment", "part", "mirrored", NULL};
    static const char *const kinds[] = {"linear", "end", "angular", NULL};
    int kind = 0;
    int64_t rod = 0, place = 0, part = 0;
    bool mirrored = false;
    cs_status st = csi_json_check_object(r, e, keys);
    if (st == CS_OK) st = csi_scn_read_word(r, e, "kind", kinds, &kind);
    const char *where = kind == CS_KIT_ANGULAR ? "segment" : "joint", *other = kind == CS_KIT_ANGULAR ? "joint" : "segment";
    if (st == CS_OK) st = csi_json_index(r, e, "rod", &rod);
    if (st == CS_OK) st = csi_json_index(r, e, where, &place);
    if (st == CS_OK && json_object_get(e, other))
        st = csi_json_fail_key(r, other, CS_ERR_PARSE, "a %s element names its %s, not a %s", kinds[kind], where, other);
    if (st == CS_OK) st = csi_json_index(r, e, "part", &part);
    if (st == CS_OK) st = csi_json_bool(r, e, "mirrored", true, &mirrored);
    if (st == CS_OK && part >= f->nparts[kind])
        st = csi_json_fail_key(r, "part", CS_ERR_INVALID, "%lld is out of range (the kit has %lld %s parts)",
                               (long long)part, (long long)f->nparts[kind], kinds[kind]);
    if (st == CS_OK) c->uses[kind][part]++;
    return st;
}

static cs_status read_design(csi_json_reader *r, const json_t *d, int64_t i, void *ctx)
{
    /* a C-shell design's numbers, or an orthogonal grid's (docs/formats.md "Kit") */
    static const char *const shell_keys[] = {"file", "rest_energy", "deployed_energy", "deviation", "elements", NULL};
    static const char *const grid_keys[] = {"file", "F_start", "F", "energy_term", "target_term", "energy",
                                            "deviation", "elements", "structure", NULL};
    static const char *const structures[] = {"cshell", "orthogonal", NULL};
    cs_kit_file *f = ((kit_read *)ctx)->f;
    const char *file = NULL;
    double x = 0;
    const json_t *els = NULL;
    int family = 0;
    cs_status st = json_object_get(d, "structure") ? csi_scn_read_word(r, d, "structure", structures, &family) : CS_OK;
    if (st == CS_OK && i > 0 && strcmp(f->structure, structures[family]) != 0)
        st = csi_json_fail_key(r, "structure", CS_ERR_INVALID, "a %s design in a kit of %s designs (one kit is of "
                               "one structure family)", structures[family], f->structure);
    if (st == CS_OK) f->structure = structures[family];
    const char *const *keys = family ? grid_keys : shell_keys;
    if (st == CS_OK) st = csi_json_check_object(r, d, keys);
    if (st == CS_OK) st = csi_json_string(r, d, "file", true, &file);
    for (int k = 1; strcmp(keys[k], "elements") != 0 && st == CS_OK; ++k) {
        st = csi_json_number(r, d, keys[k], false, &x);
        if (st == CS_OK && json_object_get(d, keys[k]) && !(x >= 0))
            st = csi_json_fail_key(r, keys[k], CS_ERR_INVALID, "%g is negative", x);
    }
    if (st == CS_OK) st = csi_json_array(r, d, "elements", true, &els);
    return st == CS_OK ? csi_json_each(r, els, "elements", read_element, ctx) : st;
}

/* The optional designs, their elements' parts checked and counted against the parts' counts. */
static cs_status read_designs(csi_json_reader *r, const json_t *root, cs_kit_file *f)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "designs", false, &arr);
    if (st != CS_OK || !arr) return st;
    f->ndesigns = (int64_t)json_array_size(arr);
    int64_t total = f->nparts[0] + f->nparts[1] + f->nparts[2];
    int64_t *buf = cs_calloc((size_t)total + 1, sizeof(int64_t)), **uses;
    if (!buf) return csi_scn_nomem(r);
    kit_read c = {f, 0, {buf, buf + f->nparts[0], buf + f->nparts[0] + f->nparts[1]}};
    uses = c.uses;
    st = csi_json_each(r, arr, "designs", read_design, &c);
    for (int k = 0; k < CS_KIT_NKINDS && st == CS_OK; ++k)
        for (int64_t i = 0; i < f->nparts[k] && st == CS_OK; ++i)
            if (uses[k][i] != f->counts[k][i] && json_object_get(json_array_get(json_object_get(root, part_keys[k]),
                                                                               (size_t)i), "count")) {
                size_t m1 = csi_json_push_key(r, part_keys[k]), m2 = csi_json_push_index(r, (size_t)i);
                st = csi_json_fail_key(r, "count", CS_ERR_INVALID, "%lld, but the designs' elements use it %lld times",
                                       (long long)f->counts[k][i], (long long)uses[k][i]);
                csi_json_pop(r, m2), csi_json_pop(r, m1);
            }
    cs_free(buf);
    return st;
}

static cs_kit_file *read_kit(csi_json_reader *r, const json_t *root)
{
    static const char *const keys[] = {"format", "length_scale", "projection_energy", "linear_parts", "end_parts",
                                       "angular_parts_deg", "reuse", "designs", NULL};
    cs_kit_file *f = cs_calloc(1, sizeof *f);
    if (!f) {
        csi_scn_nomem(r);
        return NULL;
    }
    const char *format = NULL;
    double P = 0;
    cs_status st = csi_json_check_object(r, root, NULL);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_KIT_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                               CS_KIT_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_positive(r, root, "length_scale", true, &f->length_scale);
    if (st == CS_OK) st = csi_json_number(r, root, "projection_energy", false, &P);
    if (st == CS_OK && !(P >= 0)) st = csi_json_fail_key(r, "projection_energy", CS_ERR_INVALID, "%g is negative", P);
    if (st == CS_OK) st = read_parts(r, root, f);
    if (st == CS_OK) st = read_designs(r, root, f);
    if (st != CS_OK) cs_kit_file_destroy(&f);
    return f;
}

static void *read_kit_doc(csi_json_reader *r, const json_t *root) { return read_kit(r, root); }

cs_kit_file *cs_kit_file_parse(const char *text, const char *source, cs_error *err)
{
    return csi_json_read_text(text, source, "<kit>", read_kit_doc, err);
}

cs_kit_file *cs_kit_file_load(const char *path, cs_error *err) { return csi_json_read_path(path, "kit", read_kit_doc, err); }

int64_t cs_kit_file_nparts(const cs_kit_file *f, cs_kit_kind kind) { return f->nparts[kind]; }
const double *cs_kit_file_parts(const cs_kit_file *f, cs_kit_kind kind) { return f->parts[kind]; }
const double *cs_kit_file_values(const cs_kit_file *f) { return f->values; }
const double *cs_kit_file_written(const cs_kit_file *f, cs_kit_kind kind) { return f->written[kind]; }
int64_t cs_kit_file_nvalues(const cs_kit_file *f) { return f->nparts[0] * 2 + f->nparts[1] + f->nparts[2]; }
const int64_t *cs_kit_file_counts(const cs_kit_file *f, cs_kit_kind kind) { return f->counts[kind]; }
double cs_kit_file_length_scale(const cs_kit_file *f) { return f->length_scale; }
int64_t cs_kit_file_ndesigns(const cs_kit_file *f) { return f->ndesigns; }
const char *cs_kit_file_structure(const cs_kit_file *f) { return f->structure; }
