/* cshell — linkage input and output: OBJ line-graph import, ElasticRods cross-section JSON,
 * swept-solid mesh export (OBJ / PLY).
 *
 * Design note (import). An OBJ line graph (`v x y z`, `l i j`, as written by the ElasticRods
 * project and by Blender) has one vertex per joint or rod end and one straight `l` per piece of
 * rod between them. Rods are found by continuing straight through every vertex: at a vertex of
 * valence 3 or 4 the incident lines are paired greedily, most opposite pair first (largest
 * angle), so valence 4 gives two rods crossing and valence 3 one rod passing plus one rod ending
 * there; valence 1 is a free rod end. At a valence-2 vertex the two lines continue one rod only
 * when their angle exceeds continue_angle_deg; by default (180°) they never do, and the vertex is
 * a corner joint where two rod ends meet — the ElasticRods convention, and the only one under
 * which the shipped linkages are bipartite (their corners reach 178°, while rods bend by up to
 * 20° at crossings). A vertex becomes a joint when two different rods touch it; a vertex on one
 * rod only is an interior point of a segment's rest polyline or a free end (joint -1 with its
 * point). Segments run between consecutive joints (or a free end) along each rod, in rod order,
 * so the result feeds cs_linkage_create directly. Valence > 4 is an error.
 *
 * Design note (export). A scene is a set of polylines with a material frame (d1, d2) per edge and
 * one section outline (u along d1, v along d2). At every polyline vertex the outline is placed in
 * the average of the adjacent edges' frames (a mitre-like joint), at the ends in the end edge's
 * frame; consecutive rings are joined by quads and both ends are capped by one polygon, so every
 * tube is a closed, consistently oriented (outward) 2-manifold. OBJ gets `v`/`f` records, PLY
 * (ASCII) gets float x y z, optionally a float per-vertex scalar (e.g. stress) and its colour
 * (cs_render_colormap). Files are written through the atomic writer (cshell/io.h). */
#ifndef CSHELL_LINKAGE_IO_H
#define CSHELL_LINKAGE_IO_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/rod.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- OBJ line-graph import ---------------------------------------------------------- */

/* Options of the import. */
typedef struct cs_linkage_obj_def {
    cs_rod_edge_props props;   /* properties of every edge (must be set: EA, B, GJ > 0) */
    double scale;              /* factor applied to the coordinates (0.001: mm to m); default 1 */
    double continue_angle_deg; /* valence-2 vertices whose lines meet at more than this angle
                                  continue one rod; default 180 (never: always a corner joint) */
    int64_t edges_per_segment; /* copied into the linkage definition; default 10 */
} cs_linkage_obj_def;

/* Defaults: scale 1, corners at every valence-2 vertex, 10 edges per segment, zero props. */
cs_linkage_obj_def cs_linkage_obj_def_default(void);

/* An imported linkage: a ready definition plus what was read (all arrays owned). */
typedef struct cs_linkage_obj {
    cs_linkage_def def;           /* pass to cs_linkage_create; valid until destroyed */
    int64_t nvertices, nlines;    /* OBJ records read */
    int64_t nrods;                /* rods found (= rod ids 0 .. nrods-1 of the segments) */
    int64_t nfree_ends;           /* rod ends that are not joints */
    int64_t *vertex_joint;        /* nvertices: joint index of each OBJ vertex (0-based), or -1 */
    int64_t *joint_vertex;        /* njoints: OBJ vertex (0-based) of each joint */
    /* storage behind def */
    double *joint_positions;
    cs_linkage_segment_def *segments;
    double *points;
} cs_linkage_obj;

/* Read an OBJ line graph (path) into out (zeroed first). Errors name "<path>:<line>" for
 * malformed `v`/`l` records, indices out of range, zero-length and duplicate lines (CS_ERR_PARSE),
 * and the vertex for topology problems (valence > 4, a rod without any joint). */
cs_status cs_linkage_def_from_obj(const char *path, const cs_linkage_obj_def *opts, cs_linkage_obj *out,
                                  cs_error *err);
/* Same from text in memory; source labels the messages. */
cs_status cs_linkage_def_from_obj_text(const char *text, const char *source, const cs_linkage_obj_def *opts,
                                       cs_linkage_obj *out, cs_error *err);
/* Free what an import holds and zero it (safe on a zeroed or failed import). */
void cs_linkage_obj_destroy(cs_linkage_obj *obj);

/* ---- ElasticRods cross-section JSON --------------------------------------------------- */

/* A cross-section file {"type": "Rectangle", "young": E, "poisson": ν, "params": [w, h]}
 * (exactly these keys; only the Rectangle type is read: width w along d1, height h along d2,
 * in the file's length unit). */
typedef struct cs_section_json {
    cs_section_def section; /* kind, width and height set, the rest defaults */
    double young;           /* E (file units) */
    double poisson;         /* ν, in (-1, 0.5) */
} cs_section_json;

/* Read a cross-section JSON file strictly ("<path>: <field>: <problem>" messages). */
cs_status cs_section_json_load(const char *path, cs_section_json *out, cs_error *err);
/* Same from text; source labels the messages. */
cs_status cs_section_json_parse(const char *text, const char *source, cs_section_json *out, cs_error *err);

/* ---- swept-solid export --------------------------------------------------------------- */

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
