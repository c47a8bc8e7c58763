/* Internal layout of a loaded scenario (scenario.c); its materials and sections are the
 * records of the shared readers (material_section.h), also used by the linkage and design
 * formats. */
#ifndef CS_IO_SCENARIO_INTERNAL_H
#define CS_IO_SCENARIO_INTERNAL_H

#include "cshell/scenario_format.h"
#include "cshell/section.h"

/* A named material: Young's modulus, shear modulus, density. */
typedef struct cs_scn_material {
    char *name;
    double E;       /* Pa */
    double G;       /* Pa (given, or E / (2 (1 + nu))) */
    double density; /* kg/m³, 0 when not given */
} cs_scn_material;

/* A named cross-section, built once and shared by every edge that uses it. */
typedef struct cs_scn_section {
    char *name;
    cs_section *section;
} cs_scn_section;

/* A rod with the storage behind its public view. The view comes first: its name is then
 * the record's first member, as for materials and sections (lookup by name relies on it). */
typedef struct cs_scn_rod {
    cs_scenario_rod view;
    char *name;
    int64_t material;          /* index into materials */
    int64_t *edge_section;     /* ne indices into sections */
    const char **section_name; /* ne names (borrowed from sections) */
    const cs_section **edge_sec; /* ne sections (borrowed from sections) */
    double *rest;              /* 3 nv */
    double *initial;           /* nvars */
    cs_scenario_support *supports;
    cs_scenario_force *forces;
    cs_rod *rod;
    cs_rod_problem *problem;
} cs_scn_rod;

struct cs_scenario {
    char *name;
    double gravity[3];
    cs_newton_def newton;
    int64_t nmaterials, nsections, nrods;
    cs_scn_material *materials;
    cs_scn_section *sections;
    cs_scn_rod *rods;
    cs_scenario_rod *views; /* nrods: the rods' views, contiguous for def */
    cs_scenario_def def;    /* the definition lent to the solver */
};

#endif
