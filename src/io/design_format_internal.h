/* Internal layout of a loaded design file, shared by reading (design_format.c) and the
 * fabrication layout (layout.c). */
#ifndef CS_IO_DESIGN_FORMAT_INTERNAL_H
#define CS_IO_DESIGN_FORMAT_INTERNAL_H

#include <jansson.h>

#include "cshell/design_format.h"
#include "io/scenario_internal.h"

struct cs_design_file {
    char *name;
    char *source;  /* file name for messages */
    json_t *extra; /* the linkage-format keys: name, description, materials, sections, material,
                      section, deployment, actuation (as joints), pin_joint */
    int64_t nmaterials, nsections;
    cs_scn_material *materials;
    cs_scn_section *sections;
    int64_t material, section; /* the beams' */
    cs_rod_edge_props props;
    double width, thickness; /* section extents along u and v (m) */
    int64_t nnodes;
    double *nodes; /* 2 nnodes */
    int64_t ncurves;
    cs_design_curve *curves;
    int64_t **curve_nodes;
    int *family; /* ncurves: 0 or 1 */
    int64_t k;
    cs_design_def def; /* curves point into curves */
    cs_design *design;
    double *q;
};

#endif
