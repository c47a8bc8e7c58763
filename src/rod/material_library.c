/* The named materials (include/cshell/material_library.h; sources in docs/formats.md). */
#include <string.h>

#include "cshell/material_library.h"

static const cs_library_material library[] = {
    /* glass-fibre reinforced polymer tubes of composite gridshells: E and the limit stress of
     * Douthe, Baverel & Caron 2006 (J. IASS 47(1)); density and ν typical of pultruded GFRP */
    {"GFRP", 25e9, 0.3, 1850, 400e6, "Douthe, Baverel, Caron 2006 (IASS journal 47(1))"},
    /* acetal copolymer: Ensinger TECAFORM AH natural data sheet (tensile modulus, yield stress) */
    {"POM-C", 2.8e9, 0.35, 1410, 67e6, "Ensinger TECAFORM AH data sheet"},
    /* glycol-modified PET: Eastman Eastar 6763 data sheet (tensile modulus, stress at yield) */
    {"PETG", 2.0e9, 0.38, 1270, 50e6, "Eastman Eastar copolyester 6763 data sheet"},
    /* birch plywood along the face grain: bending modulus and characteristic bending strength */
    {"birch_plywood", 10e9, 0.3, 680, 40e6, "Handbook of Finnish Plywood (Finnish Forest Industries Federation, 2002)"},
    /* aluminium alloy 6061-T6: ASM Aerospace Specification Metals data sheet */
    {"aluminium_6061_T6", 68.9e9, 0.33, 2700, 276e6, "ASM Aerospace Specification Metals, 6061-T6 data sheet"},
    /* hardened and tempered spring steel strip (EN 10132-4 C75S, yield about 0.8 of the tensile
     * strength of 1400 MPa) */
    {"spring_steel", 210e9, 0.29, 7850, 1100e6, "EN 10132-4 (C75S, hardened and tempered)"},
};

int64_t cs_material_library_count(void) { return (int64_t)(sizeof library / sizeof library[0]); }

const cs_library_material *cs_material_library_get(int64_t i)
{
    return i >= 0 && i < cs_material_library_count() ? &library[i] : NULL;
}

const cs_library_material *cs_material_library_find(const char *name)
{
    for (int64_t i = 0; name && i < cs_material_library_count(); ++i)
        if (strcmp(library[i].name, name) == 0) return &library[i];
    return NULL;
}
