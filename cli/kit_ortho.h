/* `cshell kit` on orthogonal gridshells (cshell.ortho/1 inputs; docs/cli.md, docs/kit.md). */
#ifndef CS_CLI_KIT_ORTHO_H
#define CS_CLI_KIT_ORTHO_H

#include "cshell/cshell.h"
#include "kit_fab.h"
#include "kit_mpi.h"
#include "kit_sweep.h"

/* What the kit of orthogonal grids takes from the command line of `cshell kit`. */
typedef struct cs_cli_kit_ortho_args {
    int ninputs;
    const char *const *inputs;
    const char *output;
    const int *parts; /* per kind */
    int seed;
    double stiffness, w_target, w_projection;
    const int *iterations;     /* of stage 1 and 2 */
    int threads;               /* designs evaluated at once in the stages */
    const cs_cli_procs *procs; /* rank 0 reports and writes */
    const cs_cli_kit_fab_args *fab; /* the cut pieces (kit_fab.h) */
    cs_cli_kit_sweep_row *row; /* --sweep: the count's row, filled when the outputs were written (else NULL) */
    const char *kit;           /* --project: the one grid built from this kit's parts (thesis §5.8), else NULL */
    bool verbose;              /* a line per process: the grids it solved and its solves */
    int weight_rounds;         /* stage 1's rounds in w_c and its factor between them (cs_kit_opt_def) */
    double weight_growth;
    int snap_steps;            /* the least steps of a move to a new q̃ (cs_kit_opt_def) */
} cs_cli_kit_ortho_args;

/* The kit of orthogonal grids: every input's grid laid out and solved, the elements of all projected
 * onto the parts, optionally the two stages (cli/kit_stages.h), every grid rebuilt from its parts and
 * solved; kit.json and one picture per grid, with a stage report.json and history.csv, and the cut
 * pieces' sheets, parts list and assembly lists (kit_fab.h). The exit code. */
int cs_cli_kit_ortho(const cs_cli_kit_ortho_args *a);
/* The linear elements of a's grids laid out on their surfaces (-1 with err set when one does not
 * load): what bounds a sweep's counts (kit_sweep.h). */
int64_t cs_cli_kit_ortho_linear_elements(const cs_cli_kit_ortho_args *a, cs_error *err);

#endif
