/* "cshell.ortho/1" files: an orthogonal gridshell's surface, isolines and lamellas (design note in
 * cshell/kit_ortho_format.h; the format: docs/formats.md). */
#include <string.h>

#include "cshell/io.h"
#include "cshell/kit_ortho_format.h"
#include "cshell/surface_format.h"
#include "io/json_read.h"
#include "io/material_section.h"

struct cs_ortho_file {
    cs_surface *surface;
    cs_kit_ortho_def def;
    double extent[2]; /* the lamella section's thickness (along u) and height (along v), m */
    char *name;
};

void cs_ortho_file_destroy(cs_ortho_file **f)
{
    if (!f || !*f) return;
    cs_surface_destroy(&(*f)->surface);
    cs_free((*f)->name);
    cs_free(*f);
    *f = NULL;
}

const cs_surface *cs_ortho_file_surface(const cs_ortho_file *f) { return f->surface; }
cs_kit_ortho_def cs_ortho_file_def(const cs_ortho_file *f) { return f->def; }
const char *cs_ortho_file_name(const cs_ortho_file *f) { return f->name; }
double cs_ortho_file_lamella_height(const cs_ortho_file *f) { return f->extent[1]; }
double cs_ortho_file_lamella_thickness(const cs_ortho_file *f) { return f->extent[0]; }

/* The lamellas' edge properties from the file's materials, sections and the two names. */
static cs_status read_lamella(csi_json_reader *r, const json_t *root, cs_rod_edge_props *props, double extent[2])
{
    csi_scn_material *mats = NULL;
    csi_scn_section *secs = NULL;
    int64_t nm = 0, ns = 0, im = -1, is = -1;
    cs_status st = csi_scn_read_named(r, root, "materials", sizeof *mats, csi_scn_read_material, (void **)&mats, &nm);
    if (st == CS_OK) st = csi_scn_read_named(r, root, "sections", sizeof *secs, csi_scn_read_section, (void **)&secs, &ns);
    const char *keys[2] = {"material", "section"};
    for (int k = 0; k < 2 && st == CS_OK; ++k) {
        const json_t *v = json_object_get(root, keys[k]);
        if (!v) {
            st = csi_json_fail_key(r, keys[k], CS_ERR_PARSE, "required field is missing");
            break;
        }
        size_t mark = csi_json_push_key(r, keys[k]);
        st = k == 0 ? csi_scn_read_ref(r, v, mats, sizeof *mats, nm, "material", &im)
                    : csi_scn_read_ref(r, v, secs, sizeof *secs, ns, "section", &is);
        csi_json_pop(r, mark);
    }
    if (st == CS_OK) {
        *props = csi_scn_edge_props(&mats[im], secs[is].section);
        csi_scn_section_extent(secs[is].section, extent);
        if (props->B[2] < props->B[0])
            st = csi_json_fail_key(r, "section", CS_ERR_INVALID,
                                   "'%s' is stiffer about v than about u (B_uu %.6g > B_vv %.6g): the lamella's "
                                   "strong axis, its height along v, must lie along the surface normal",
                                   secs[is].name, props->B[0], props->B[2]);
    }
    for (int64_t i = 0; i < nm; ++i) cs_free(mats[i].name);
    for (int64_t i = 0; i < ns; ++i) cs_free(secs[i].name), cs_section_destroy(&secs[i].section);
    cs_free(mats), cs_free(secs);
    return st;
}

/* The surface file named by root's "surface", relative to the directory of r's source. */
static cs_status read_surface_file(csi_json_reader *r, const json_t *root, cs_surface **out)
{
    const char *rel = NULL;
    cs_status st = csi_json_string(r, root, "surface", true, &rel);
    if (st != CS_OK) return st;
    if (!rel[0]) return csi_json_fail_key(r, "surface", CS_ERR_INVALID, "is empty");
    const char *slash = rel[0] == '/' ? NULL : strrchr(r->source, '/');
    size_t dir = slash ? (size_t)(slash - r->source) + 1 : 0, len = dir + strlen(rel) + 1;
    char *path = cs_malloc(len);
    if (!path) return csi_scn_nomem(r);
    memcpy(path, r->source, dir);
    memcpy(path + dir, rel, strlen(rel) + 1);
    *out = cs_surface_load(path, r->err);
    cs_free(path);
    return *out ? CS_OK : (r->err ? r->err->status : CS_ERR_INVALID);
}

static cs_ortho_file *read_ortho(csi_json_reader *r, const json_t *root)
{
    static const char *const keys[] = {"format", "name", "description", "surface", "nu", "nv", "edges_per_segment",
                                       "materials", "sections", "material", "section", NULL};
    const char *format = NULL, *text = NULL;
    cs_status st = csi_json_check_object(r, root, NULL);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_ORTHO_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                               CS_ORTHO_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    cs_ortho_file *f = st == CS_OK ? cs_calloc(1, sizeof *f) : NULL;
    if (st == CS_OK && !f) st = csi_scn_nomem(r);
    if (st == CS_OK) {
        f->def = cs_kit_ortho_def_default();
        st = csi_json_string(r, root, "name", false, &text);
    }
    if (st == CS_OK && text && !(f->name = cs_strdup(text))) st = csi_scn_nomem(r);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &text);
    if (st == CS_OK) st = csi_json_integer(r, root, "nu", true, 2, 4096, &f->def.nu);
    if (st == CS_OK) st = csi_json_integer(r, root, "nv", true, 2, 4096, &f->def.nv);
    if (st == CS_OK) st = csi_json_integer(r, root, "edges_per_segment", false, 5, 1000, &f->def.edges_per_segment);
    if (st == CS_OK) st = read_lamella(r, root, &f->def.props, f->extent);
    if (st == CS_OK) st = read_surface_file(r, root, &f->surface);
    if (st != CS_OK) cs_ortho_file_destroy(&f);
    return f;
}

static void *read_ortho_doc(csi_json_reader *r, const json_t *root) { return read_ortho(r, root); }

cs_ortho_file *cs_ortho_file_parse(const char *text, const char *source, cs_error *err)
{
    return csi_json_read_text(text, source, "<orthogonal grid>", read_ortho_doc, err);
}

cs_ortho_file *cs_ortho_file_load(const char *path, cs_error *err)
{
    return csi_json_read_path(path, "orthogonal grid", read_ortho_doc, err);
}

bool cs_ortho_file_is(const char *path)
{
    char *text = cs_read_file(path, NULL, NULL);
    if (!text) return false;
    json_error_t je;
    json_t *root = json_loads(text, 0, &je);
    cs_free(text);
    const json_t *fmt = root ? json_object_get(root, "format") : NULL;
    bool is = fmt && json_is_string(fmt) && strcmp(json_string_value(fmt), CS_ORTHO_FORMAT) == 0;
    if (root) json_decref(root);
    return is;
}
