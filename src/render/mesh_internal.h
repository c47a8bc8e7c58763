/* The swept tube of one polyline, shared by the mesh writers (mesh_export.c: OBJ / PLY of
 * segments; deployed_export.c: OBJ groups and glTF of whole beams): the outline ring at a
 * vertex, placed in the averaged material frame and ordered counter-clockwise about the
 * polyline direction, so that quads between consecutive rings face outward (design note in
 * cshell/mesh_export.h). */
#ifndef CS_RENDER_MESH_INTERNAL_H
#define CS_RENDER_MESH_INTERNAL_H

#include "cshell/io.h"
#include "cshell/mesh_export.h"

/* Ring of polyline vertex j: m points (3 m coordinates) p_j + s (u_k d1 + v_k d2), with the
 * outline's vertices reversed where needed for the counter-clockwise order; normals (optional,
 * 3 m): the outward unit normal of the side that starts at each ring point (side k joins ring
 * points k and k + 1). Returns +1 when ring point k is outline vertex k, -1 when it is m - 1 - k. */
int csi_mesh_ring(const cs_export_polyline *p, int64_t j, const double *outline, int m, double scale, double *xyz,
                   double *side_normals);

/* The faces of one tube of n rings of m points whose first vertex has index base (0-based):
 * quads (ring_j[k], ring_j[k+1], ring_j+1[k+1], ring_j+1[k]) facing outward, then the start cap
 * (normal -t) and the end cap (+t); OBJ `f` records (1-based) or PLY face lines. */
cs_status csi_mesh_tube_faces(cs_atomic_file *f, int64_t base, int64_t n, int m, bool ply, cs_error *err);

#endif
