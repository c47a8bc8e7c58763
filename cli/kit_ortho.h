/* `cshell kit` on orthogonal gridshells (cshell.ortho/1 inputs; docs/cli.md, docs/kit.md). */
#ifndef CS_CLI_KIT_ORTHO_H
#define CS_CLI_KIT_ORTHO_H

#include "cshell/cshell.h"

/* What the kit of orthogonal grids takes from the command line of `cshell kit`. */
typedef struct cs_cli_kit_ortho_args {
    int ninputs;
    const char *const *inputs;
    const char *output;
    const int *parts; /* per kind */
    int seed;
    double stiffness, w_target, w_projection;
} cs_cli_kit_ortho_args;

/* The direct kit of orthogonal grids: every input's grid laid out and solved, the elements of all
 * projected onto the parts, every grid rebuilt from its parts and solved; kit.json and one
 * picture per grid. The exit code. */
int cs_cli_kit_ortho(const cs_cli_kit_ortho_args *a);

#endif
