/* cshell — CAD exports of a deployed linkage state: OBJ with named groups, DXF R12 with 3D
 * polylines, binary glTF 2.0 and a joint table (docs/formats.md "Deployed-state exports").
 *
 * Design note. A deployed state is seen as beams, not segments: each rod of the linkage is one
 * beam, named like the cut files (cshell/fab.h): its family's letter (A for family 0, B for 1)
 * and its number within the family from 1, in rod order (the curve order of a design). The
 * segments of a rod overlap on the joint edge centred on each joint they share (cshell/linkage.h),
 * so the beam's centreline is their chain with that edge kept once and split at its midpoint, the
 * rod's point at the joint (a closed rod's beam starts and ends at that point of its closing
 * joint: its centreline closes there); its per-edge material frames come along, and a per-vertex value (von
 * Mises stress) is the larger of the two at the shared vertices. Each beam is swept as one tube
 * with the section's outline (cshell/mesh_export.h). The joints carry their deployed position,
 * normal and opening angle. The writers only format this data, through the atomic writer
 * (cshell/io.h); a Rhino .3dm file is not written (it needs openNURBS). */
#ifndef CSHELL_DEPLOYED_EXPORT_H
#define CSHELL_DEPLOYED_EXPORT_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One beam (one rod of the linkage). */
typedef struct cs_deployed_beam {
    char name[24];   /* "A1", "B3": family letter and number within the family */
    int family;      /* 0 (A) or 1 (B) */
    int64_t rod;     /* the linkage's rod index */
    int64_t count;   /* centreline points (>= 2) */
    double *points;  /* 3 count (m) */
    double *d1, *d2; /* 3 (count - 1): material directors per edge */
    double *values;  /* count per-vertex values (Pa), or NULL */
} cs_deployed_beam;

/* A deployed state: beams, joints and the section outline (all owned; cs_deployed_free). */
typedef struct cs_deployed {
    int64_t nbeams;
    cs_deployed_beam *beams;   /* family A first, then B, each by number */
    int64_t njoints;
    double *joint_positions;   /* 3 njoints (m) */
    double *joint_normals;     /* 3 njoints, unit */
    double *joint_angles;      /* njoints opening angles (rad) */
    int outline_count;         /* section outline vertices (>= 3) */
    double *outline;           /* (u, v) pairs (m) */
    double value_min, value_max; /* colour range of the values (Pa); value_min >= value_max: data range */
} cs_deployed;

/* The deployed state of lk at its accepted state, swept with section's outline. values: optional
 * per-vertex values (cs_linkage_von_mises order: segment by segment, each rod's vertices), or NULL.
 * The colour range is [0, max(values)] (set value_min/value_max after the call to change it).
 * CS_ERR_INVALID for a NULL linkage or section or non-finite values, CS_ERR_NOMEM. */
cs_status cs_deployed_from_linkage(cs_linkage *lk, const cs_section *section, const double *values,
                                   cs_deployed *out, cs_error *err);
/* Release the arrays of d and zero it (safe on a zeroed or failed one). */
void cs_deployed_free(cs_deployed *d);

/* Mesh sizes of one beam's tube: vertices and faces (quads and the two end caps) as in the OBJ. */
void cs_deployed_beam_counts(const cs_deployed *d, int64_t beam, int64_t *nvertices, int64_t *nfaces);

/* OBJ (metres): per beam a group named after it with its tube (v / f), then per beam a group
 * "<name>_centerline" with its centreline as one `l` polyline, then a group "joints" with one
 * `p` point per joint, in joint order. */
cs_status cs_deployed_write_obj(const cs_deployed *d, const char *path, cs_error *err);
/* DXF R12 (millimetres, $INSUNITS 4): each beam's centreline as a 3D POLYLINE on layer
 * "FAMILY_A" or "FAMILY_B", each joint as a POINT on layer "JOINTS". */
cs_status cs_deployed_write_dxf(const cs_deployed *d, const char *path, cs_error *err);
/* Binary glTF 2.0 (metres): one mesh per beam (POSITION, NORMAL, COLOR_0 = the value through
 * cs_render_colormap over the colour range, uint32 triangle indices) under one node named after
 * the beam, all children of a root node "cshell" that turns cshell's z up into glTF's y up. */
cs_status cs_deployed_write_glb(const cs_deployed *d, const char *path, cs_error *err);
/* CSV: joint,x,y,z,nx,ny,nz,opening_angle_deg (metres, one row per joint, %.17g). */
cs_status cs_deployed_write_joints_csv(const cs_deployed *d, const char *path, cs_error *err);

/* All four files of lk's accepted state at once (cs_deployed_from_linkage, then each writer; a
 * NULL path is skipped): what `cshell deploy` and `cshell optimize` write. After a failure none of
 * them is left (those written before it are removed). */
cs_status cs_deployed_export(cs_linkage *lk, const cs_section *section, const double *values, const char *obj_path,
                             const char *dxf_path, const char *glb_path, const char *joints_csv_path, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
