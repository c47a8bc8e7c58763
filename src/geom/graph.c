/* Two-colouring of a graph by breadth-first search (see graph.h). */
#include "geom/graph.h"

#include <stdlib.h>
#include <string.h>

/* The cycle closed by the edge u-v: the tree paths of u and v to their common ancestor. */
static void odd_cycle(int64_t u, int64_t v, int64_t label, const int64_t *parent, const int64_t *parent_label,
                      const int64_t *depth, csi_graph_conflict *c)
{
    c->u = u, c->v = v, c->label = label;
    c->ncycle = 0;
    int64_t down[CSI_GRAPH_CYCLE_MAX], ndown = 0; /* v's side, collected upwards */
    c->cycle[c->ncycle++] = label;
    int64_t x = u, y = v, total = 1;
    while (x != y) {
        if (depth[x] >= depth[y]) {
            if (c->ncycle < CSI_GRAPH_CYCLE_MAX) c->cycle[c->ncycle++] = parent_label[x];
            x = parent[x];
        } else {
            if (ndown < CSI_GRAPH_CYCLE_MAX) down[ndown++] = parent_label[y];
            y = parent[y];
        }
        ++total;
    }
    while (ndown > 0 && c->ncycle < CSI_GRAPH_CYCLE_MAX) c->cycle[c->ncycle++] = down[--ndown];
    c->ncycle = total;
}

cs_status csi_graph_two_colour(int64_t nv, const int64_t *start, const int64_t *adj, const int64_t *label,
                               int *colour, csi_graph_conflict *conflict)
{
    size_t n = nv > 0 ? (size_t)nv : 1;
    int64_t *queue = cs_malloc(sizeof(int64_t) * n), *parent = cs_malloc(sizeof(int64_t) * n);
    int64_t *parent_label = cs_malloc(sizeof(int64_t) * n), *depth = cs_malloc(sizeof(int64_t) * n);
    cs_status st = queue && parent && parent_label && depth ? CS_OK : CS_ERR_NOMEM;
    for (int64_t i = 0; i < nv && st == CS_OK; ++i) colour[i] = -1;
    for (int64_t root = 0; root < nv && st == CS_OK; ++root) {
        if (colour[root] >= 0) continue;
        int64_t head = 0, tail = 0;
        colour[root] = 0, parent[root] = -1, parent_label[root] = -1, depth[root] = 0;
        queue[tail++] = root;
        while (head < tail && st == CS_OK) {
            int64_t u = queue[head++];
            for (int64_t k = start[u]; k < start[u + 1]; ++k) {
                int64_t v = adj[k];
                if (v < 0) continue;
                if (colour[v] < 0) {
                    colour[v] = 1 - colour[u], parent[v] = u, parent_label[v] = label[k], depth[v] = depth[u] + 1;
                    queue[tail++] = v;
                } else if (colour[v] == colour[u]) {
                    if (conflict) odd_cycle(u, v, label[k], parent, parent_label, depth, conflict);
                    st = CS_ERR_INVALID;
                    break;
                }
            }
        }
    }
    cs_free(queue), cs_free(parent), cs_free(parent_label), cs_free(depth);
    return st;
}

cs_status csi_graph_two_colour_sequences(int64_t nv, const int64_t *len, const int64_t *const *seq,
                                         const int64_t *owner, int *colour, csi_graph_conflict *conflict)
{
    int64_t *start = cs_malloc(sizeof(int64_t) * ((size_t)(nv > 0 ? nv : 0) + 1));
    if (!start) return CS_ERR_NOMEM;
    start[0] = 0;
    for (int64_t i = 0; i < nv; ++i) start[i + 1] = start[i] + len[i];
    size_t m = start[nv] > 0 ? (size_t)start[nv] : 1;
    int64_t *adj = cs_malloc(sizeof(int64_t) * m), *label = cs_malloc(sizeof(int64_t) * m);
    cs_status st = adj && label ? CS_OK : CS_ERR_NOMEM;
    for (int64_t i = 0; i < nv && st == CS_OK; ++i)
        for (int64_t k = 0; k < len[i]; ++k) {
            int64_t t = seq[i][k];
            adj[start[i] + k] = owner[2 * t] == i ? owner[2 * t + 1] : owner[2 * t];
            label[start[i] + k] = t;
        }
    if (st == CS_OK) st = csi_graph_two_colour(nv, start, adj, label, colour, conflict);
    cs_free(start), cs_free(adj), cs_free(label);
    return st;
}
