/* Bounding-volume hierarchy: top-down build (binned SAH or median splits) and the
 * nearest-primitive traversal (design note in bvh.h). */
#include "geom/bvh.h"

#include <math.h>
#include <string.h>

#define BINS 16
/* Below this depth the surface-area heuristic chooses the splits; deeper, median splits bound
 * the depth (and so the traversal stack). */
#define SAH_DEPTH 40

typedef struct builder {
    const double *boxes; /* 6 per primitive */
    double *cent;        /* 3 per primitive: box centres */
    int64_t *order;
    csi_bvh_node *nodes;
    int64_t nnodes;
    csi_bvh_split split;
    int depth;
} builder;

typedef struct box {
    double lo[3], hi[3];
} box;

static void box_empty(box *b)
{
    for (int k = 0; k < 3; ++k) b->lo[k] = INFINITY, b->hi[k] = -INFINITY;
}

static void box_grow(box *b, const double *lo, const double *hi)
{
    for (int k = 0; k < 3; ++k) {
        if (lo[k] < b->lo[k]) b->lo[k] = lo[k];
        if (hi[k] > b->hi[k]) b->hi[k] = hi[k];
    }
}

/* Half the surface area (the heuristic's probability of a ray hitting it, up to a factor). */
static double half_area(const box *b)
{
    double d[3];
    for (int k = 0; k < 3; ++k) d[k] = b->hi[k] > b->lo[k] ? b->hi[k] - b->lo[k] : 0;
    return d[0] * d[1] + d[1] * d[2] + d[2] * d[0];
}

static void swap_i64(int64_t *a, int64_t *b)
{
    int64_t t = *a;
    *a = *b, *b = t;
}

/* Reorder order[lo, hi) so that entry k has the k-th smallest centre along axis, smaller or equal
 * ones before it and greater or equal after (Hoare's selection). */
static void select_nth(builder *b, int axis, int64_t lo, int64_t hi, int64_t k)
{
    int64_t *o = b->order;
    const double *c = b->cent;
    while (hi - lo > 1) {
        int64_t mid = lo + (hi - lo) / 2;
        /* median of three as the pivot */
        double x = c[3 * o[lo] + axis], y = c[3 * o[mid] + axis], z = c[3 * o[hi - 1] + axis];
        double pivot = x < y ? (y < z ? y : (x < z ? z : x)) : (x < z ? x : (y < z ? z : y));
        int64_t i = lo, j = hi - 1;
        while (i <= j) {
            while (c[3 * o[i] + axis] < pivot) ++i;
            while (c[3 * o[j] + axis] > pivot) --j;
            if (i <= j) swap_i64(&o[i++], &o[j--]);
        }
        if (k <= j) hi = j + 1;
        else if (k >= i) lo = i;
        else return;
    }
}

/* Median split along the longest axis of the centres' box cb; returns the split point. */
static int64_t median_split(builder *b, const box *cb, int64_t begin, int64_t end)
{
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (cb->hi[k] - cb->lo[k] > cb->hi[axis] - cb->lo[axis]) axis = k;
    int64_t mid = begin + (end - begin) / 2;
    select_nth(b, axis, begin, end, mid);
    return mid;
}

static int bin_of(double c, double lo, double scale)
{
    int i = (int)((c - lo) * scale);
    return i < 0 ? 0 : (i >= BINS ? BINS - 1 : i);
}

/* Binned surface-area heuristic (Wald 2007, "On fast construction of SAH-based bounding volume
 * hierarchies"): the best of BINS − 1 planes per axis. Returns the split point after
 * partitioning, 0 for "make a leaf", -1 when no plane separates the primitives. */
static int64_t sah_split(builder *b, const box *node, const box *cb, int64_t begin, int64_t end)
{
    int64_t n = end - begin;
    double best = INFINITY;
    int best_axis = -1, best_plane = 0;
    for (int axis = 0; axis < 3; ++axis) {
        double ext = cb->hi[axis] - cb->lo[axis];
        if (!(ext > 0)) continue;
        double scale = BINS / ext;
        int64_t count[BINS] = {0};
        box bins[BINS];
        for (int i = 0; i < BINS; ++i) box_empty(&bins[i]);
        for (int64_t i = begin; i < end; ++i) {
            int64_t p = b->order[i];
            int k = bin_of(b->cent[3 * p + axis], cb->lo[axis], scale);
            ++count[k];
            box_grow(&bins[k], b->boxes + 6 * p, b->boxes + 6 * p + 3);
        }
        /* right-to-left sweep: cost of the right side of each plane */
        double right_cost[BINS];
        box acc;
        box_empty(&acc);
        int64_t nr = 0;
        for (int i = BINS - 1; i > 0; --i) {
            box_grow(&acc, bins[i].lo, bins[i].hi);
            nr += count[i];
            right_cost[i] = (double)nr * half_area(&acc);
        }
        box_empty(&acc);
        int64_t nl = 0;
        for (int i = 1; i < BINS; ++i) {
            box_grow(&acc, bins[i - 1].lo, bins[i - 1].hi);
            nl += count[i - 1];
            if (nl == 0 || nl == n) continue;
            double cost = (double)nl * half_area(&acc) + right_cost[i];
            if (cost < best) best = cost, best_axis = axis, best_plane = i;
        }
    }
    if (best_axis < 0) return -1;
    /* one box test per child against one triangle test per primitive of a leaf */
    if (n <= CSI_BVH_LEAF && (double)n * half_area(node) <= half_area(node) + best) return 0;
    double scale = BINS / (cb->hi[best_axis] - cb->lo[best_axis]);
    int64_t i = begin, j = end - 1;
    while (i <= j) {
        if (bin_of(b->cent[3 * b->order[i] + best_axis], cb->lo[best_axis], scale) < best_plane) ++i;
        else swap_i64(&b->order[i], &b->order[j--]);
    }
    return i;
}

static void build(builder *b, int64_t ni, int64_t begin, int64_t end, int depth)
{
    csi_bvh_node *nd = &b->nodes[ni];
    box bb, cb;
    box_empty(&bb), box_empty(&cb);
    for (int64_t i = begin; i < end; ++i) {
        int64_t p = b->order[i];
        box_grow(&bb, b->boxes + 6 * p, b->boxes + 6 * p + 3);
        box_grow(&cb, b->cent + 3 * p, b->cent + 3 * p);
    }
    memcpy(nd->lo, bb.lo, sizeof bb.lo), memcpy(nd->hi, bb.hi, sizeof bb.hi);
    if (depth > b->depth) b->depth = depth;
    int64_t n = end - begin, mid = -1;
    if (n == 1) mid = 0;
    else if (b->split == CSI_BVH_SAH && depth < SAH_DEPTH) mid = sah_split(b, &bb, &cb, begin, end);
    if (mid < 0 && n <= CSI_BVH_LEAF) mid = 0;
    if (mid == 0) {
        nd->first = begin, nd->count = n;
        return;
    }
    if (mid < 0) mid = median_split(b, &cb, begin, end);
    int64_t child = b->nnodes;
    b->nnodes += 2;
    nd->first = child, nd->count = 0;
    build(b, child, begin, mid, depth + 1);
    build(b, child + 1, mid, end, depth + 1);
}

cs_status csi_bvh_build(const double *boxes, int64_t n, csi_bvh_split split, csi_bvh *out, cs_error *err)
{
    memset(out, 0, sizeof *out);
    CS_ASSERT(boxes && n > 0);
    builder b = {.boxes = boxes, .split = split, .nnodes = 1};
    b.cent = cs_malloc((size_t)n * 3 * sizeof *b.cent);
    b.order = cs_malloc((size_t)n * sizeof *b.order);
    b.nodes = cs_malloc((size_t)(2 * n - 1) * sizeof *b.nodes); /* a full binary tree over n leaves at most */
    if (!b.cent || !b.order || !b.nodes) {
        cs_free(b.cent), cs_free(b.order), cs_free(b.nodes);
        return cs_error_set(err, CS_ERR_NOMEM, "bounding-volume hierarchy: out of memory (%lld primitives)",
                            (long long)n);
    }
    for (int64_t i = 0; i < n; ++i) {
        b.order[i] = i;
        for (int k = 0; k < 3; ++k) b.cent[3 * i + k] = 0.5 * (boxes[6 * i + k] + boxes[6 * i + 3 + k]);
    }
    build(&b, 0, 0, n, 0);
    cs_free(b.cent);
    /* median splits below SAH_DEPTH halve the count: log2(2^63) more levels at most */
    CS_ASSERT(b.depth < CSI_BVH_STACK);
    /* leaves of several primitives leave most of the 2 n - 1 nodes unused */
    csi_bvh_node *shrunk = cs_realloc(b.nodes, (size_t)b.nnodes * sizeof *b.nodes);
    if (!shrunk) {
        cs_free(b.nodes), cs_free(b.order);
        return cs_error_set(err, CS_ERR_NOMEM, "bounding-volume hierarchy: out of memory (%lld primitives)",
                            (long long)n);
    }
    *out = (csi_bvh){.nnodes = b.nnodes, .nodes = shrunk, .order = b.order, .depth = b.depth};
    return CS_OK;
}

void csi_bvh_free(csi_bvh *b)
{
    if (!b) return;
    cs_free(b->nodes), cs_free(b->order);
    memset(b, 0, sizeof *b);
}

/* Squared distance from x to the node's box (0 inside). */
static double box_sqdist(const csi_bvh_node *nd, const double x[3])
{
    double s = 0;
    for (int k = 0; k < 3; ++k) {
        double d = x[k] < nd->lo[k] ? nd->lo[k] - x[k] : (x[k] > nd->hi[k] ? x[k] - nd->hi[k] : 0);
        s += d * d;
    }
    return s;
}

double csi_bvh_nearest(const csi_bvh *b, const double x[3], double best, csi_bvh_visit visit, void *ctx,
                       int64_t *nodes, int64_t *prims)
{
    struct {
        int64_t node;
        double lb;
    } stack[CSI_BVH_STACK];
    int top = 0;
    int64_t nn = 1, np = 0;
    stack[top].node = 0, stack[top++].lb = box_sqdist(&b->nodes[0], x);
    while (top > 0) {
        --top;
        if (!(stack[top].lb < best)) continue;
        const csi_bvh_node *nd = &b->nodes[stack[top].node];
        if (nd->count > 0) {
            for (int64_t i = nd->first; i < nd->first + nd->count; ++i) {
                double d = visit(ctx, b->order[i], best);
                if (d < best) best = d;
            }
            np += nd->count;
            continue;
        }
        int64_t near = nd->first, far = nd->first + 1;
        double dn = box_sqdist(&b->nodes[near], x), df = box_sqdist(&b->nodes[far], x);
        nn += 2;
        if (df < dn) {
            int64_t t = near;
            near = far, far = t;
            double s = dn;
            dn = df, df = s;
        }
        /* the far child below the near one, so that the near one is searched first */
        if (df < best) stack[top].node = far, stack[top++].lb = df;
        if (dn < best) stack[top].node = near, stack[top++].lb = dn;
    }
    if (nodes) *nodes += nn;
    if (prims) *prims += np;
    return best;
}
