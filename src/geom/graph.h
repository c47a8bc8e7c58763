/* Two-colouring of a graph (internal): the rod families of a linkage and the curve families of a
 * design are the two colours of a bipartite graph (vertices = rods or curves, edges = the joints
 * or nodes they share), checked by the linkage, the linkage format and the design format.
 *
 * Design note: the graph is given as adjacency lists (CSR: vertex v's neighbours adj[start[v]
 * .. start[v+1]), each with the label of its edge, e.g. the joint), in the order in which each
 * caller wants them visited, so that the first conflict found, which its error message names,
 * is the same as that of a breadth-first search over the caller's own data. Roots are taken in
 * vertex order and get colour 0. */
#ifndef CS_GEOM_GRAPH_H
#define CS_GEOM_GRAPH_H

#include "cshell/base.h"

/* Labels of the odd cycle kept for messages (a longer cycle is cut; ncycle counts all). */
#define CSI_GRAPH_CYCLE_MAX 128

/* The first conflict of a two-colouring: adjacent vertices u (being scanned) and v of the
 * same colour, through the edge labelled label, and the odd cycle it closes. */
typedef struct csi_graph_conflict {
    int64_t u, v, label;
    /* the cycle's edge labels: label, then the tree edges from u up to the common ancestor of
     * u and v, then those from the ancestor down to v */
    int64_t ncycle;
    int64_t cycle[CSI_GRAPH_CYCLE_MAX];
} csi_graph_conflict;

/* Two-colour the graph of nv vertices by breadth-first search into colour (nv entries, 0 or 1);
 * neighbours adj[k] < 0 are skipped (no vertex there, e.g. a free end). CS_OK when the graph is
 * bipartite; CS_ERR_INVALID at the first conflict (filled into *conflict, may be NULL);
 * CS_ERR_NOMEM. No error report: callers word their own messages. */
cs_status csi_graph_two_colour(int64_t nv, const int64_t *start, const int64_t *adj, const int64_t *label,
                               int *colour, csi_graph_conflict *conflict);

/* The same for sequences that share items (rods through joints, curves through nodes): vertex i
 * is the sequence seq[i] of len[i] items, item t lies on the sequences owner[2t] and
 * owner[2t + 1] (-1: none), and i's neighbours are the other owners of its items in sequence
 * order, each labelled by its item. */
cs_status csi_graph_two_colour_sequences(int64_t nv, const int64_t *len, const int64_t *const *seq,
                                         const int64_t *owner, int *colour, csi_graph_conflict *conflict);

#endif
