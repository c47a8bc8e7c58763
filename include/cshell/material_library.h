/* cshell — named materials: Young's modulus, Poisson's ratio, density and yield (or design)
 * stress of materials that C-shells and gridshells are built from, usable by name in the
 * "materials" objects of the input formats ({"name": "PETG"}, docs/formats.md "Material library",
 * where each value's source is cited). Typical values: a real build should use its supplier's. */
#ifndef CSHELL_MATERIAL_LIBRARY_H
#define CSHELL_MATERIAL_LIBRARY_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* One named material. */
typedef struct cs_library_material {
    const char *name;    /* e.g. "PETG" (matched case-sensitively) */
    double E;            /* Young's modulus (Pa) */
    double nu;           /* Poisson's ratio */
    double density;      /* kg/m³ */
    double yield_stress; /* yield stress, or for materials without yield the design strength (Pa) */
    const char *source;  /* where the values come from (short citation) */
} cs_library_material;

/* Number of materials in the library. */
int64_t cs_material_library_count(void);
/* Material i (0 <= i < count; NULL outside). */
const cs_library_material *cs_material_library_get(int64_t i);
/* The material of that name, or NULL. */
const cs_library_material *cs_material_library_find(const char *name);

#ifdef __cplusplus
}
#endif
#endif
