/* cshell command-line tool: subcommand dispatch. */
#include <stdio.h>
#include <string.h>

#include "cshell/cshell.h"

int main(int argc, char **argv)
{
    if (argc > 1 && strcmp(argv[1], "--version") == 0) {
        printf("cshell %s\n", cs_version());
        return 0;
    }
    fprintf(stderr, "usage: cshell <command> [options]\n");
    return 2;
}
