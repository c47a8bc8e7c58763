/* cshell — triangle-mesh files: target surfaces read from OBJ and PLY (ascii and binary),
 * written as OBJ (docs/formats.md, "Target surfaces").
 *
 * Design note. Both readers are strict and bounded: every problem is one line naming the file
 * and the line (OBJ, ascii PLY and the PLY header) or the element (binary PLY), e.g.
 * "surface.obj: line 12: face index 57 is out of range (40 vertices)"; nothing is guessed.
 * Polygons are split into fans of triangles from their first corner. A PLY header's element
 * counts are checked against the size of the data before anything is allocated, so a short
 * file cannot ask for gigabytes. Vertices that no face uses are kept (they do not change
 * closest points; the bounding box is that of the triangles). Texture coordinates become the
 * mesh's per-vertex uvs: in OBJ a vertex used with several different `vt` (a seam) is copied,
 * once per texture coordinate, so the mesh may have more vertices than the file. Coordinates are
 * in metres (scale converts). */
#ifndef CSHELL_TRIMESH_FORMAT_H
#define CSHELL_TRIMESH_FORMAT_H

#include "cshell/base.h"
#include "cshell/trimesh.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Options of the mesh readers. */
typedef struct cs_trimesh_read_def {
    double scale;         /* factor applied to the coordinates (0.001: millimetres to metres); default 1 */
    bool drop_degenerate; /* drop zero-area triangles (cs_trimesh_def) instead of refusing the file;
                             default false */
} cs_trimesh_read_def;

/* Defaults: scale 1, zero-area triangles refused. */
cs_trimesh_read_def cs_trimesh_read_def_default(void);

/* Read path as OBJ (".obj") or PLY (".ply"), by its extension in any case; opts NULL:
 * defaults. CS_ERR_IO when it cannot be read, CS_ERR_PARSE for malformed content,
 * CS_ERR_INVALID for a mesh that cannot be built (zero-area triangles, coordinates beyond
 * 1e150). NULL on error. */
cs_trimesh *cs_trimesh_load(const char *path, const cs_trimesh_read_def *opts, cs_error *err);
/* OBJ text (NUL-terminated) into a mesh; source labels the messages. Reads `v` (x y z, with an
 * optional w or r g b after them, ignored), `vt` (u [v [w]]) and `f` (corners v, v/vt, v//vn or
 * v/vt/vn; negative indices count back from the last vertex read); ignores comments, `vn`, `vp`,
 * `o`, `g`, `s`, `usemtl`, `mtllib` and the other display records; refuses `l` and `p` (this is a
 * surface reader), free-form geometry and unknown records. */
cs_trimesh *cs_trimesh_parse_obj_text(const char *text, const char *source, const cs_trimesh_read_def *opts,
                                      cs_error *err);
/* PLY data (ascii, binary_little_endian or binary_big_endian 1.0) into a mesh: element
 * "vertex" with x, y, z of any numeric type and optional texture coordinates (u v, s t,
 * texture_u texture_v or texture_s texture_t), element "face" with the list "vertex_indices"
 * (or "vertex_index") of integer type, counted by any integer type; other properties and
 * elements are skipped. */
cs_trimesh *cs_trimesh_parse_ply_buffer(const void *data, size_t size, const char *source,
                                        const cs_trimesh_read_def *opts, cs_error *err);
/* Write mesh as OBJ (atomically; numbers %.17g, so reading it back gives the same doubles):
 * `v` lines, `vt` lines when it has uvs, `f a b c` (or `f a/a b/b c/c`). */
cs_status cs_trimesh_write_obj(const cs_trimesh *mesh, const char *path, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
