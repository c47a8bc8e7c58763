/* Materials and cross-sections of the JSON input formats, shared by the rod scenario
 * (cshell.scenario/1, scenario.c) and the linkage format (cshell.linkage/1, linkage_format.c).
 *
 * Design note: both formats have the same "materials" object ({"name": {"E", "nu" | "G",
 * "density", "yield_stress"}}) and "sections" object ({"name": {"type": "rectangle" | "ellipse" | "L" |
 * "polygon", ...}}), read by the same functions so that the syntax and the messages stay
 * identical. Records of a named list have `char *name` as their first member (lookup by name
 * relies on it). Internal to the io layer. */
#ifndef CS_IO_MATERIAL_SECTION_H
#define CS_IO_MATERIAL_SECTION_H

#include "cshell/rod.h"
#include "cshell/section.h"
#include "io/json_read.h"

/* A named material: Young's modulus, shear modulus, density, yield stress. */
typedef struct csi_scn_material {
    char *name;
    double E;       /* Pa */
    double G;       /* Pa (given, or E / (2 (1 + nu))) */
    double density; /* kg/m³, 0 when not given */
    double yield_stress; /* Pa, 0 when not given (the stress constraint of design optimization) */
} csi_scn_material;

/* A named cross-section, built once and shared by every edge that uses it. */
typedef struct csi_scn_section {
    char *name;
    cs_section *section;
} csi_scn_section;

/* Report "out of memory" at the current path. */
cs_status csi_scn_nomem(csi_json_reader *r);
/* A string field that must be one of words (NULL-terminated); *out gets its index. */
cs_status csi_scn_read_word(csi_json_reader *r, const json_t *obj, const char *key, const char *const *words,
                           int *out);
/* Position of name among n records of the given size whose first member is `char *name`, or -1. */
int64_t csi_scn_find_name(const void *records, size_t size, int64_t n, const char *name);
/* The current value v names one of the records (what: "material", "section"); *out its index. */
cs_status csi_scn_read_ref(csi_json_reader *r, const json_t *v, const void *records, size_t size, int64_t n,
                          const char *what, int64_t *out);

/* Reader of one named entry (material or section) into the record rec. */
typedef cs_status (*csi_scn_entry_fn)(csi_json_reader *r, const char *name, const json_t *v, void *rec);
/* One material entry into a csi_scn_material (rec). */
cs_status csi_scn_read_material(csi_json_reader *r, const char *name, const json_t *v, void *rec);
/* One section entry into a csi_scn_section (rec): the section is built (meshed) here. */
cs_status csi_scn_read_section(csi_json_reader *r, const char *name, const json_t *v, void *rec);
/* The required, non-empty object root[key] of named records, one reader per entry (records of
 * the given size allocated into *out; *count counts the entries touched, also on failure, so
 * that the caller frees what was allocated). */
cs_status csi_scn_read_named(csi_json_reader *r, const json_t *root, const char *key, size_t size,
                            csi_scn_entry_fn read, void **out, int64_t *count);
/* Edge properties from a material and a section: EA = E A, B = E (I_uu, I_uv, I_vv), GJ = G J,
 * ρA (thesis §2.1; u along d1, v along d2). */
cs_rod_edge_props csi_scn_edge_props(const csi_scn_material *m, const cs_section *sec);
/* The section's extents along u and v (m): its outline's bounding box (width and height). */
void csi_scn_section_extent(const cs_section *sec, double extent[2]);

#endif
