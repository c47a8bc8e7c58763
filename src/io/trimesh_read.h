/* What the OBJ and PLY mesh readers share (internal to io): the growing arrays of the mesh being
 * read, with the place in the file of each triangle, and the last step that builds the
 * cs_trimesh and words its problems with those places (design note in cshell/trimesh_format.h). */
#ifndef CS_IO_TRIMESH_READ_H
#define CS_IO_TRIMESH_READ_H

#include "cshell/trimesh_format.h"

typedef struct csi_mesh_read {
    const char *source;
    cs_trimesh_read_def opts;
    const char *where_kind; /* how a triangle's place reads: "line" (OBJ, ascii PLY) or "face" (binary PLY) */
    int64_t index_base;     /* added to vertex indices in messages: 1 for OBJ, 0 for PLY */
    int64_t nv, nt, cap_v, cap_t;
    double *v, *uv;  /* 3 nv coordinates, 2 nv texture coordinates (NULL: none) */
    int64_t *origin; /* nv: the file's vertex of each vertex (OBJ seam copies), or NULL: itself */
    int64_t *t;      /* 3 nt vertex indices */
    int64_t *where;  /* nt: line or face of each triangle */
    cs_error *err;
} csi_mesh_read;

/* Start reading source with opts (NULL: defaults); an invalid scale is reported (CS_ERR_INVALID). */
cs_status csi_mesh_read_init(csi_mesh_read *r, const char *source, const cs_trimesh_read_def *opts,
                             const char *where_kind, int64_t index_base, cs_error *err);
/* Room for nv vertices (with uvs when uv) and nt triangles in all; false (and an out-of-memory
 * report) when it cannot be had. */
bool csi_mesh_read_reserve(csi_mesh_read *r, int64_t nv, int64_t nt, bool uv);
/* Append a vertex (uv may be NULL when the mesh has none); false when out of memory. */
bool csi_mesh_read_vertex(csi_mesh_read *r, const double x[3], const double *uv);
/* Append the fan of triangles (c[0], c[k], c[k + 1]) of a polygon of n ≥ 3 corners at place
 * where; false when out of memory. */
bool csi_mesh_read_polygon(csi_mesh_read *r, const int64_t *c, int64_t n, int64_t where);
/* x (the file's numbers) times the scale into out; false (with a report naming place) when
 * a coordinate is not finite or beyond 1e150 once scaled. */
bool csi_mesh_read_scale(csi_mesh_read *r, const double x[3], double out[3], const char *place);
/* Next token of *s separated by any of the characters of blanks, NUL-terminated in place (*s
 * advanced past it); NULL at the end of the text. */
char *csi_mesh_read_token(char **s, const char *blanks);
/* Build the mesh (NULL and a report naming the place on a problem); frees the arrays. */
cs_trimesh *csi_mesh_read_finish(csi_mesh_read *r);
/* Free the arrays (after a failure). */
void csi_mesh_read_free(csi_mesh_read *r);

#endif
