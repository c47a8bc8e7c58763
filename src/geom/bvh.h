/* Bounding-volume hierarchy of axis-aligned boxes over primitives given by their boxes, and the
 * nearest-primitive traversal (internal; the hierarchy of cs_trimesh, see cshell/trimesh.h).
 *
 * Design note. Built top-down: each node's primitives are split by the binned surface-area
 * heuristic (16 bins of the box centres along each axis; the split of least
 * area-weighted count), or, for comparison, at the median centre along the longest axis. A
 * node of at most CSI_BVH_LEAF primitives whose split would cost more than testing them all
 * becomes a leaf. Below depth 40 (and where the heuristic cannot separate the primitives) the
 * median split is used, so the depth stays below 40 + log2(n) and a traversal stack of
 * CSI_BVH_STACK entries always suffices. The nodes form one array with the two children of a
 * node next to each other; the leaves index ranges of one permutation of the primitives. */
#ifndef CS_GEOM_BVH_H
#define CS_GEOM_BVH_H

#include "cshell/base.h"

#define CSI_BVH_LEAF 4
#define CSI_BVH_STACK 128

typedef struct csi_bvh_node {
    double lo[3], hi[3];
    int64_t first; /* leaf: first entry in order; inner node: index of the left child (right = first + 1) */
    int64_t count; /* leaf: number of primitives (> 0); inner node: 0 */
} csi_bvh_node;

typedef struct csi_bvh {
    int64_t nnodes;
    csi_bvh_node *nodes; /* nodes[0] is the root */
    int64_t *order;      /* the primitives in leaf order */
    int depth;           /* levels below the root */
} csi_bvh;

typedef enum csi_bvh_split { CSI_BVH_SAH = 0, CSI_BVH_MEDIAN = 1 } csi_bvh_split;

/* Build over n > 0 primitives with boxes[6 i .. 6 i + 6) = (lo, hi). */
cs_status csi_bvh_build(const double *boxes, int64_t n, csi_bvh_split split, csi_bvh *out, cs_error *err);
/* Free the arrays and zero the hierarchy. */
void csi_bvh_free(csi_bvh *b);

/* Squared distance from x to primitive prim, for the traversal; may record the primitive as
 * the best so far in ctx. */
typedef double (*csi_bvh_visit)(void *ctx, int64_t prim, double best);
/* Visit the primitives whose boxes could hold a point closer to x than the best squared
 * distance so far (starting at best, +inf for none), nearest boxes first; returns the best
 * squared distance found. Counts the boxes and primitives tested into *nodes and *prims when
 * not NULL. */
double csi_bvh_nearest(const csi_bvh *b, const double x[3], double best, csi_bvh_visit visit, void *ctx,
                       int64_t *nodes, int64_t *prims);

#endif
