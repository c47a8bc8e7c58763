/* cshell internal — triangle meshes of simple polygons (beam cross-sections).
 *
 * Design note: no triangulation library is available under a free licence in
 * Debian, so this module builds a conforming Delaunay mesh itself: the polygon
 * boundary is subdivided into segments no longer than h, a triangular lattice of
 * spacing h fills the interior (points kept at least h/2 from the boundary so
 * they lie outside every segment's diametral circle), all points are inserted
 * incrementally with Lawson flips, boundary segments missing from the
 * triangulation are split at their midpoints until all are present (as in
 * Ruppert's refinement, J. Algorithms 18, 1995), and the triangles outside the
 * polygon are removed. The result is checked: every segment is an edge, every
 * triangle is positively oriented and the areas sum to the polygon area.
 * The small polygon helpers are shared with the section module. */
#ifndef CS_SECTION_MESH2D_H
#define CS_SECTION_MESH2D_H

#include "cshell/base.h"

/* A triangle mesh of a polygon. */
typedef struct csi_mesh2d {
    int nv;      /* vertices */
    double *xy;  /* 2 nv coordinates */
    int nt;      /* triangles */
    int *tri;    /* 3 nt vertex indices, counter-clockwise */
    int nb;      /* boundary vertices (= boundary edges) */
    int *bnd;    /* nb vertex indices along the boundary, counter-clockwise;
                    edge k joins bnd[k] and bnd[(k + 1) % nb] */
} csi_mesh2d;

/* Twice the signed area of triangle (a, b, c): positive when counter-clockwise. */
double csi_mesh2d_orient2d(const double a[2], const double b[2], const double c[2]);
/* Signed area of the polygon of n vertices (positive when counter-clockwise). */
double csi_mesh2d_polygon_area(int n, const double *xy);
/* True when p is strictly inside the polygon (crossing-number test). */
bool csi_mesh2d_polygon_contains(int n, const double *xy, const double p[2]);
/* Distance from p to the segment [a, b]. */
double csi_mesh2d_segment_distance(const double a[2], const double b[2], const double p[2]);
/* True when closed segments [a, b] and [c, d] share a point. */
bool csi_mesh2d_segments_touch(const double a[2], const double b[2], const double c[2], const double d[2]);
/* Bounding box [lo, hi] of n points. */
void csi_mesh2d_polygon_box(int n, const double *xy, double lo[2], double hi[2]);

/* Key of the undirected edge (a, b) among nv vertices: min(a, b) nv + max(a, b). */
int64_t csi_mesh2d_edge_key(int nv, int a, int b);
/* qsort/bsearch comparison of int64_t values. */
int csi_mesh2d_cmp_key(const void *pa, const void *pb);
/* Sorted keys of the 3 nt edges of triangles tri (interior edges appear twice), malloc'd. */
int64_t *csi_mesh2d_edge_keys(int nv, int nt, const int *tri);

/* Largest mesh csi_mesh2d_build makes, in points (estimated by csi_mesh2d_point_estimate):
 * about 2 s to mesh and solve (a 1e6-point section took 15 s). */
#define CSI_MESH2D_POINTS_MAX 2e5
/* About how many points a mesh of element size h of the polygon has: one per h²√3/2 of
 * area (the lattice) plus one per h of perimeter (the boundary). */
double csi_mesh2d_point_estimate(int n, const double *poly, double h);
/* Binary exponent e of the largest |coordinate| of n points (max |x| in [2^e, 2^(e+1)); 0 when
 * all are 0): multiplying by 2^-e brings them to unit size. */
int csi_mesh2d_scale_exponent(int n, const double *xy);
/* Multiply the 2 n coordinates by 2^e: exact unless a result overflows or underflows, so a
 * computation on the scaled points gives exactly the scaled results. */
void csi_mesh2d_scale(int n, double *xy, int e);

/* Mesh a simple counter-clockwise polygon (n vertices, no repeated vertex) with
 * elements of size about h. The polygon is meshed at unit size (scaled by a power of 2, see
 * csi_mesh2d_scale), so the result does not depend on its magnitude; a polygon with
 * non-finite coordinates or a mesh of more than CSI_MESH2D_POINTS_MAX points is refused
 * (CS_ERR_INVALID). On failure m is left empty. */
cs_status csi_mesh2d_build(int n, const double *poly, double h, csi_mesh2d *m, cs_error *err);
/* Check that every polygon edge is covered by mesh boundary edges, that all triangles
 * are counter-clockwise and that their areas sum to the polygon area (CS_ERR_NUMERIC). */
cs_status csi_mesh2d_check(const csi_mesh2d *m, int n, const double *poly, cs_error *err);
/* Release the arrays of a mesh and empty it. */
void csi_mesh2d_free(csi_mesh2d *m);

#endif
