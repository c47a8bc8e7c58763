/* The closest point of one triangle to a point, with the feature it lies on (internal; used by
 * the mesh queries of trimesh.c and checked against brute force in tests/test_trimesh.c). */
#ifndef CS_GEOM_TRIANGLE_H
#define CS_GEOM_TRIANGLE_H

#include "cshell/trimesh.h"

/* Closest point of a triangle and the feature it lies on. */
typedef struct csi_triangle_point {
    double point[3];
    double sqdist;
    double bary[3];             /* weights of a, b, c */
    cs_trimesh_feature feature; /* face, edge or vertex */
    int local;                  /* edge k joins corners k and (k + 1) % 3; vertex k is corner k; -1: face */
} csi_triangle_point;

/* The closest point to x of the triangle of corners v[0], v[1], v[2] (a proper triangle, n the
 * unit normal of (v1 − v0) × (v2 − v0)). */
void csi_triangle_closest(const double *const v[3], const double n[3], const double x[3], csi_triangle_point *out);

#endif
