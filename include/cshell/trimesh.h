/* cshell — triangle meshes with closest-point queries: the target surfaces of design
 * optimization (thesis §3.5, eq. 3.4: the projection P_surf onto the target surface).
 *
 * Design note. A mesh is built once from a definition (copied and checked: indices in range,
 * finite coordinates below 1e150 in magnitude, so that squared distances stay finite, and no
 * triangle of numerically zero area) and never changes. Creation also builds a bounding-volume
 * hierarchy of axis-aligned boxes (binned surface-area heuristic, at most 4 triangles a leaf),
 * so a closest-point query visits O(log n) boxes near the query and a few triangles. A query
 * returns the closest point p(x), which feature of its triangle it lies on (the interior, one
 * of the three edges, one of the three vertices) and the derivatives of the squared-distance
 * function d(x) = ½‖x − p(x)‖²: the gradient x − p and, per feature, the exact Hessian (the
 * feature is flat: the face's n nᵀ, an edge's I − e eᵀ, a vertex's I). d is C¹ everywhere and
 * its Hessian jumps where the closest feature changes. Queries only read the mesh: any number
 * of threads may query one mesh at once; they allocate nothing.
 *
 * A triangle is "degenerate" when twice its area is at most 64 ε ℓ² (ε the double precision,
 * ℓ its longest edge: its vertices are collinear up to rounding, and its normal meaningless)
 * or below 1e-280 (too small for its normal to be computed). Such triangles are refused by
 * default; drop_degenerate removes them instead (they add nothing to a surface: in a closed
 * or bordered surface their points lie on other triangles' edges), and very thin but proper
 * triangles are kept and handled exactly. */
#ifndef CSHELL_TRIMESH_H
#define CSHELL_TRIMESH_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A triangle mesh with its bounding-volume hierarchy (immutable once made). */
typedef struct cs_trimesh cs_trimesh;

/* What to build a mesh from (all arrays are copied). */
typedef struct cs_trimesh_def {
    int64_t nvertices;        /* > 0 */
    const double *vertices;   /* 3 nvertices coordinates (metres) */
    int64_t ntriangles;       /* > 0 */
    const int64_t *triangles; /* 3 ntriangles vertex indices, 0-based, any orientation */
    const double *uvs;        /* optional 2 nvertices texture coordinates (u, v) per vertex; NULL: none */
    bool drop_degenerate;     /* remove degenerate triangles instead of refusing them; default false */
} cs_trimesh_def;

/* Empty definition: no vertices or triangles, no uvs, degenerate triangles refused. */
cs_trimesh_def cs_trimesh_def_default(void);
/* Copy and check def, build the hierarchy. Errors (CS_ERR_INVALID) name the first bad vertex or
 * triangle ("trimesh: triangle 7 (vertices 3, 4, 5) has zero area"). NULL on error. */
cs_trimesh *cs_trimesh_create(const cs_trimesh_def *def, cs_error *err);
/* Free a mesh and null the pointer (accepts a pointer to NULL). */
void cs_trimesh_destroy(cs_trimesh **mesh);

/* Number of vertices. */
int64_t cs_trimesh_nvertices(const cs_trimesh *mesh);
/* Number of triangles (after dropping degenerate ones). */
int64_t cs_trimesh_ntriangles(const cs_trimesh *mesh);
/* Degenerate triangles removed at creation (0 unless drop_degenerate). */
int64_t cs_trimesh_ndropped(const cs_trimesh *mesh);
/* Vertex coordinates, 3 per vertex (owned by the mesh). */
const double *cs_trimesh_vertices(const cs_trimesh *mesh);
/* Triangle vertex indices, 3 per triangle (owned by the mesh). */
const int64_t *cs_trimesh_triangles(const cs_trimesh *mesh);
/* Texture coordinates, 2 per vertex, or NULL when the mesh has none. */
const double *cs_trimesh_uvs(const cs_trimesh *mesh);
/* Unit normal of triangle t, (v1 − v0) × (v2 − v0) normalized. */
void cs_trimesh_normal(const cs_trimesh *mesh, int64_t t, double n[3]);
/* Axis-aligned bounding box of the triangles' vertices. */
void cs_trimesh_bbox(const cs_trimesh *mesh, double lo[3], double hi[3]);
/* Length of the bounding box diagonal (metres). */
double cs_trimesh_diagonal(const cs_trimesh *mesh);
/* Total area of the triangles (m²). */
double cs_trimesh_area(const cs_trimesh *mesh);

/* The feature of a triangle a closest point lies on. */
typedef enum cs_trimesh_feature {
    CS_TRIMESH_FACE = 0,   /* the open triangle */
    CS_TRIMESH_EDGE = 1,   /* the open edge `local` from vertex local to vertex (local + 1) % 3 */
    CS_TRIMESH_VERTEX = 2  /* the triangle's vertex `local` */
} cs_trimesh_feature;

/* Result of a closest-point query at x. */
typedef struct cs_trimesh_hit {
    double point[3];            /* p(x), the closest point of the mesh */
    double sqdist;              /* ‖x − p‖² */
    int64_t triangle;           /* triangle that p lies on */
    double bary[3];             /* barycentric coordinates of p in it (non-negative, sum 1) */
    cs_trimesh_feature feature; /* face, edge or vertex */
    int local;                  /* edge or vertex number within the triangle (0..2); -1 for a face */
    int64_t vertex;             /* mesh vertex of a vertex feature, else -1 */
    double normal[3];           /* the triangle's unit normal */
    double hessian[9];          /* ∂²d/∂x² of d = ½‖x − p(x)‖², row-major: n nᵀ, I − e eᵀ or I */
} cs_trimesh_hit;

/* Closest point of the mesh to x (the gradient of d is x − hit->point). Ties between
 * triangles go to the first one found. CS_ERR_INVALID when a coordinate of x is not finite or
 * exceeds 1e150 in magnitude. */
cs_status cs_trimesh_closest(const cs_trimesh *mesh, const double x[3], cs_trimesh_hit *hit, cs_error *err);
/* cs_trimesh_closest for n points x (3 n), hits[0..n). */
cs_status cs_trimesh_closest_batch(const cs_trimesh *mesh, int64_t n, const double *x, cs_trimesh_hit *hits,
                                   cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
