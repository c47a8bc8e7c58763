/* cshell — import of OBJ line graphs (as written by the ElasticRods project and by Blender) into
 * a linkage definition.
 *
 * Design note. An OBJ line graph (`v x y z`, `l i j`, as written by the ElasticRods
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
 * so the result feeds cs_linkage_create directly. Valence > 4 is an error. */
#ifndef CSHELL_LINKAGE_OBJ_H
#define CSHELL_LINKAGE_OBJ_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/rod.h"

#ifdef __cplusplus
extern "C" {
#endif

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
void cs_linkage_obj_free(cs_linkage_obj *obj);

#ifdef __cplusplus
}
#endif
#endif
