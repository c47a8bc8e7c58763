/* cshell — swept-solid meshes of rods and linkages (OBJ, PLY with a per-vertex scalar).
 *
 * Design note. A scene is a set of polylines with a material frame (d1, d2) per edge and
 * one section outline (u along d1, v along d2). At every polyline vertex the outline is placed in
 * the average of the adjacent edges' frames (a mitre-like joint), at the ends in the end edge's
 * frame; consecutive rings are joined by quads and both ends are capped by one polygon, so every
 * tube is a closed, consistently oriented (outward) 2-manifold. OBJ gets `v`/`f` records, PLY
 * (ASCII) gets float x y z, optionally a float per-vertex scalar (e.g. stress) and its colour
 * (cs_render_colormap). Files are written through the atomic writer (cshell/io.h). */
#ifndef CSHELL_MESH_EXPORT_H
#define CSHELL_MESH_EXPORT_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One polyline of the scene (arrays borrowed). */
typedef struct cs_export_polyline {
    int64_t count;        /* vertices (>= 2) */
    const double *points; /* 3 count coordinates */
    const double *d1;     /* 3 (count - 1): first material director per edge */
    const double *d2;     /* 3 (count - 1): second material director per edge */
    const double *values; /* count per-vertex scalars (e.g. stress), or NULL */
} cs_export_polyline;

/* A scene to sweep (arrays borrowed). */
typedef struct cs_export_rods {
    int64_t npolylines;
    const cs_export_polyline *polylines;
    int outline_count;      /* section outline vertices (>= 3) */
    const double *outline;  /* (u, v) pairs, simple polygon, either orientation */
    double outline_scale;   /* factor on the outline; <= 0 means 1 */
    const char *value_name; /* PLY property name of the scalar; NULL = "stress" */
    double value_min, value_max; /* colour range; value_min >= value_max: data range */
} cs_export_rods;

/* Mesh sizes of a scene: rings of outline_count vertices per polyline vertex, one quad per
 * edge and outline side, two caps per polyline. */
void cs_export_rods_counts(const cs_export_rods *scene, int64_t *nvertices, int64_t *nfaces);
/* Sweep the outline along every polyline and write a mesh to path: OBJ for ".obj", PLY ASCII for
 * ".ply" (case-insensitive), with the scalar and its colours when every polyline has values
 * (all or none must). Written atomically. */
cs_status cs_export_rods_mesh(const char *path, const cs_export_rods *scene, cs_error *err);
/* Export a linkage at state q (NULL = its accepted state): one polyline per segment (its rod's
 * vertices and material frames), swept with the section's outline. values: optional per-vertex
 * scalars, segment after segment (cs_rod_nvertices of each segment's rod), or NULL. */
cs_status cs_export_linkage_mesh(const char *path, cs_linkage *lk, const double *q, const cs_section *section,
                                 const double *values, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
