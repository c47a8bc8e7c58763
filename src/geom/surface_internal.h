/* Internals of cs_surface shared with the surface reader (src/io/surface_format.c): the check of
 * a definition, which names the first problem as data so that each caller words its location
 * (the library as "knots_u[3]", the reader with the file's JSON path). */
#ifndef CS_GEOM_SURFACE_INTERNAL_H
#define CS_GEOM_SURFACE_INTERNAL_H

#include "cshell/surface.h"

/* Where the first problem of a definition is. */
typedef enum csi_surface_field {
    CSI_SURFACE_FINE = 0,
    CSI_SURFACE_DEGREE,  /* degree[dir] */
    CSI_SURFACE_COUNT,   /* ncontrol[dir] (too few or too many control points) */
    CSI_SURFACE_KNOTS,   /* knots[dir] as a whole (missing) */
    CSI_SURFACE_KNOT,    /* knots[dir][index] */
    CSI_SURFACE_POINT,   /* control point (i, j) */
    CSI_SURFACE_WEIGHT   /* weight (i, j) */
} csi_surface_field;

typedef struct csi_surface_issue {
    csi_surface_field field;
    int dir;          /* 0: u, 1: v (degree, count, knots) */
    int64_t index;    /* knot index */
    int64_t i, j;     /* control point or weight (i along u, j along v) */
    char text[200];   /* the problem, without its location ("0.3 is below the knot before it (0.5)") */
} csi_surface_issue;

/* Check def as cs_surface_create does; true when it is fine, else out names the first problem. */
bool csi_surface_check(const cs_surface_def *def, csi_surface_issue *out);

/* A mesh chart (src/geom/surface_chart.c): a triangle mesh evaluated through its uv coordinates. */
typedef struct csi_surface_chart csi_surface_chart;
/* Copy mesh (its uvs scaled to [0, 1]² by their bounding box) and build the uv buckets; name in
 * messages. CS_ERR_INVALID without uvs or with a uv chart of no area. */
csi_surface_chart *csi_surface_chart_create(const cs_trimesh *mesh, const char *name, cs_error *err);
/* Free and null the pointer (accepts a pointer to NULL). */
void csi_surface_chart_destroy(csi_surface_chart **c);
/* S, its first derivatives (of the triangle holding (u, v)) and zero second derivatives. */
void csi_surface_chart_eval(const csi_surface_chart *c, double u, double v, cs_surface_point *out);
/* The mesh's area. */
double csi_surface_chart_area(const csi_surface_chart *c);
/* The mesh's bounding box. */
void csi_surface_chart_bbox(const csi_surface_chart *c, double lo[3], double hi[3]);

#endif
