/* Test fixture shared by the design tests: small grid designs with free stubs and random
 * offsets. na curves of family A along u = (1, 0), nb curves of family B along
 * w = (cos 1.2, sin 1.2); joint (i, j) = i w + j u (spacing 1 m) plus a random jitter, where A
 * curve i meets B curve j; a free stub node 0.45 m beyond both end joints of every curve along
 * the chord to the neighbour joint (of family A only with stubs_b false: family-B rods then end
 * at joints); random control-point offsets. Nodes: joints first (i nb + j), then the stubs. */
#ifndef CS_TEST_DESIGN_GRID_H
#define CS_TEST_DESIGN_GRID_H

#include "cshell/design.h"

/* How to build a grid design. */
typedef struct cs_test_design_grid_def {
    int na, nb;            /* curves of families A and B; default 3 x 3 */
    double jitter;         /* amplitude of the joints' random displacement (m); default 0.12 */
    double offset;         /* amplitude of the random control-point offsets (m); default 0.15 */
    bool stubs_b;          /* family-B curves end in free stubs too; default true */
    uint64_t seed;         /* of the random jitter and offsets; default 1 */
    cs_design_def options; /* control points, N, oversampling, refinement (the topology fields
                              are filled in); default cs_design_def_default() */
} cs_test_design_grid_def;

/* A built grid design and its arrays. */
typedef struct cs_test_design_grid {
    cs_design *d;
    double *q;               /* design variables (joints, stubs, offsets) */
    int64_t *nodes;          /* node lists of the curves */
    cs_design_curve *curves; /* na + nb curves, family A first */
    int64_t N;               /* edges per linkage segment */
} cs_test_design_grid;

/* Defaults (documented per field above). */
cs_test_design_grid_def cs_test_design_grid_def_default(void);
/* Build the grid of def (fails the test when the design is refused). */
void cs_test_design_grid_build(const cs_test_design_grid_def *def, cs_test_design_grid *g);
/* Free the design and the arrays. */
void cs_test_design_grid_free(cs_test_design_grid *g);

#endif
