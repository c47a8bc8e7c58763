/* cshell — the distinct stable equilibria of a linkage at one average opening angle
 * (multistability, thesis §3.9 "Multi-Stability", Fig. 3.20; docs/cli.md "cshell states").
 *
 * Design note. A C-shell deployed to an angle can rest in several stable shapes (a lattice
 * buckles up or down, and a strongly curved one can snap between shapes of different energy).
 * The search is deterministic and bounded:
 *   1. three deployments (cshell/deploy.h, eigen branching) from the linkage's accepted state to
 *      the angle: the up side forced at every critical point (perturbation +1), the down side
 *      (−1), and the side of lower energy (0);
 *   2. from every state those found, a push along each of its `modes` softest modes (lowest
 *      eigenpairs of the reduced Hessian, unit-mass metric, cshell/linkage_modes.h), both signs,
 *      by `amplitude` times the joints' xy diagonal on the joint that moves most, then a Newton
 *      solve at the same angle (states found by a push are not pushed again);
 *   3. pushes along the path: at `path_angles` of the deployments' output angles, evenly spaced
 *      between the start and the angle, the distinct stable states the three deployments passed
 *      there are pushed as in 2 (solved at that angle); every new stable state found so is
 *      continued to the angle (cs_linkage_deploy over the remaining output steps, the side of lower
 *      energy at its critical points), at most `continuations` of them, and considered there.
 *      A deployment only follows the branches that meet its path at bifurcations; a branch that
 *      ends in a fold (a saddle-node, thesis §3.4) beside the path is reached only from a state
 *      near it: on examples/designs/lattice_rbf.json the 2.7519 J state at 75° lies on a branch
 *      that folds at 85.8°, reached by a push at 82.5° (docs/cli.md "cshell states"). Each push is
 *      at most 500 Newton iterations; each continuation has the deployment's own budget.
 * An end state is kept when it is stable (lowest eigenvalue > 0) and differs from every state kept
 * so far: the rms distance of their joints after the best rigid motion (cshell/align.h), over the
 * diagonal, exceeds `tolerance`. Mirror copies are distinct states (no mirroring in the
 * alignment: a mirrored shell is another physical state of the same lattice). */
#ifndef CSHELL_STATES_H
#define CSHELL_STATES_H

#include "cshell/base.h"
#include "cshell/deploy.h"
#include "cshell/linkage.h"
#include "cshell/stress.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_STATES_MAX 32       /* states kept at most (later ones are counted as not new) */
#define CS_STATES_MAX_MODES 16 /* largest `modes` */
#define CS_STATES_NRUNS 3      /* the deployments: up, down, the lower side */
#define CS_STATES_MAX_PATH 8   /* largest `path_angles` */

/* One line of the search's progress (no newline), e.g. "state 1 pushed along mode 3 -: new stable state 3, ...". */
typedef void (*cs_states_log)(void *ctx, const char *line);

/* How to search. */
typedef struct cs_states_def {
    double angle;                        /* the average opening angle ᾱ (rad), in (0, π); required (default NAN) */
    int steps;                           /* output states of each deployment (>= 1); default 40 */
    int modes;                           /* softest modes pushed along per state, in [0, CS_STATES_MAX_MODES];
                                            default 4 */
    double amplitude;                    /* push amplitude, times the joints' xy diagonal (> 0); default 0.3 */
    double tolerance;                    /* two states are one below this rms of the aligned joints over the
                                            diagonal (> 0); default 1e-6 */
    int path_angles;                     /* output angles of the deployments, evenly spaced between the start
                                            and `angle`, where their states are pushed too (design note, 3), in
                                            [0, CS_STATES_MAX_PATH]; default 1 */
    int continuations;                   /* new stable states found there and continued to `angle`, at most
                                            (>= 0); default 8 */
    const cs_stress_material *materials; /* nsegments (borrowed): the stress of the states and deployment
                                            records; default NULL (max_von_mises NAN) */
    cs_states_log log;                   /* progress lines; default NULL (silent) */
    void *log_ctx;
} cs_states_def;

/* Defaults (documented per field above). */
cs_states_def cs_states_def_default(void);

/* A stable state found. */
typedef struct cs_stable_state {
    cs_linkage_snapshot *snapshot; /* the state (cs_linkage_snapshot_restore onto the searched linkage) */
    double *q;                     /* its reduced variables (nvars) */
    double *joints;                /* its joint positions (3 per joint, m) */
    double energy;                 /* J */
    double max_von_mises;          /* Pa (NAN without materials) */
    double lowest_eigenvalue;      /* of the reduced Hessian, unit-mass metric (1/s²) */
    char origin[96];               /* the search that found it first, e.g. "deployed, up at every critical point" */
    char signature[64];            /* its branch signature: the side ('+' up, '-' down) taken at each branch
                                      switch of the deployment it comes from (up to the path angle for a
                                      push along the path), then "/<mode><sign>" per push, then for a
                                      continued state '>' and the sides its continuation took */
    int index;                     /* order of discovery, from 1 (the numbers in origins) */
    int found;                     /* how many searches ended on it */
} cs_stable_state;

/* The solver work of a search: its deployments, pushes' Newton solves and stability checks. */
typedef struct cs_states_work {
    int64_t iterations;      /* Newton iterations (deployments and pushes) */
    int64_t factorizations;  /* numeric factorizations (the eigen-solves' included) */
    double seconds;          /* wall time of the whole search */
    double seconds_factor;   /* of which Newton factorizations */
    double seconds_assembly; /* of which gradient and Hessian assembly */
    double seconds_eigen;    /* of which eigen-solves (stability checks and the pushes' modes) */
} cs_states_work;

/* What a search found (caller-owned; cs_states_result_free). */
typedef struct cs_states_result {
    int nstates;
    cs_stable_state states[CS_STATES_MAX]; /* by energy, ascending (discovery order among equal ones) */
    int64_t nvars, njoints;
    int steps;                                /* output states per deployment (K) */
    cs_deploy_step *runs[CS_STATES_NRUNS];    /* K + 1 records each: the start state, then the output states */
    int nrecords[CS_STATES_NRUNS];            /* the converged records of each run (start included) */
    cs_status run_status[CS_STATES_NRUNS];    /* each deployment's status */
    double diagonal;                          /* the joints' xy diagonal at the start (m), the length unit */
    cs_states_work work;                      /* what it cost */
} cs_states_result;

/* Search the stable states of lk at def->angle (design note), from its accepted state, where lk is
 * left. CS_ERR_INVALID for a bad def (naming the field) or a linkage without average-angle mode;
 * failed deployments and pushes are logged, not errors. An empty result is CS_OK (nstates 0). */
cs_status cs_linkage_states(cs_linkage *lk, const cs_states_def *def, cs_states_result *res, cs_error *err);
/* Free the result's arrays and snapshots and zero it. */
void cs_states_result_free(cs_states_result *res);

#ifdef __cplusplus
}
#endif
#endif
