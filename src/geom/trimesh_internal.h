/* Internals of cs_trimesh shared with the mesh readers (src/io/trimesh_*.c): the check of a
 * definition, which names the first problem so that each caller words it (the library as
 * "triangle 7", a file reader with its line or face number). */
#ifndef CS_GEOM_TRIMESH_INTERNAL_H
#define CS_GEOM_TRIMESH_INTERNAL_H

#include "cshell/trimesh.h"
#include "geom/bvh.h"

struct cs_trimesh {
    int64_t nv, nt, ndropped;
    double *v;      /* 3 nv */
    int64_t *t;     /* 3 nt */
    double *uv;     /* 2 nv, or NULL */
    double *normal; /* 3 nt, unit */
    double lo[3], hi[3], area;
    csi_bvh bvh;
};

/* What is wrong with a definition (the first problem found). */
typedef enum csi_trimesh_problem {
    CSI_TRIMESH_FINE = 0,
    CSI_TRIMESH_EMPTY,        /* no vertices or no triangles (or NULL arrays) */
    CSI_TRIMESH_BAD_VERTEX,   /* vertex `index` has a coordinate that is not finite or beyond 1e150 */
    CSI_TRIMESH_BAD_UV,       /* vertex `index` has a texture coordinate that is not finite */
    CSI_TRIMESH_BAD_INDEX,    /* triangle `index` refers to vertex `value`, out of range */
    CSI_TRIMESH_DEGENERATE,   /* triangle `index` has (numerically) zero area */
    CSI_TRIMESH_ALL_DROPPED   /* every triangle is degenerate (drop_degenerate) */
} csi_trimesh_problem;

typedef struct csi_trimesh_check_result {
    csi_trimesh_problem problem;
    int64_t index, value;
} csi_trimesh_check_result;

/* Check def as cs_trimesh_create does (degenerate triangles only unless drop_degenerate).
 * Returns true when it is fine. */
bool csi_trimesh_check(const cs_trimesh_def *def, csi_trimesh_check_result *out);
/* True when the triangle of corners a, b, c is degenerate (cshell/trimesh.h); n gets the unit
 * normal and *area2 twice the area otherwise. */
bool csi_trimesh_degenerate(const double a[3], const double b[3], const double c[3], double n[3], double *area2);

#endif
