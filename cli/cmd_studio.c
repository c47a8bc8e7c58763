/* `cshell studio`: serve the interactive web studio (studio/, docs/studio.md) on this machine. This
 * file reads the command line; the HTTP server and the session live in studio/. */
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "../studio/studio.h"

static const char cs_studio_help[] =
    "usage: cshell studio [DESIGN.json|LINKAGE.json] [--port N] [--web DIR] [--allow-remote]\n\n"
    "Serve the interactive studio: a page with the deployed C-shell in 3D coloured by von Mises\n"
    "stress, a deployment-angle slider, the family and edit controls, the flat layout, energy and\n"
    "torque against the angle, the opening-angle histogram and exports. Prints the URL to open,\n"
    "then serves until interrupted (Ctrl-C or SIGTERM). Without a file it starts from a 7 x 7 lattice.\n\n"
    "options:\n"
    "      --port N        TCP port, default 8765 (0: any free port; the URL printed says which)\n"
    "      --web DIR       the built page (default: studio-web beside the cshell executable, which\n"
    "                      'make studio' builds)\n"
    "      --allow-remote  listen on every network interface instead of 127.0.0.1 only: anyone who\n"
    "                      can reach the machine can then use the studio (no authentication)\n"
    "      --max-body MB   largest request body, default 16 (MiB)\n"
    "  -h, --help          show this help\n\n"
    "exit codes: 0 stopped by a signal, 2 usage error, 3 invalid design, 4 file or port not\n"
    "usable (also a missing web folder), 6 internal error.\n";

enum { O_PORT, O_WEB, O_REMOTE, O_MAXBODY, O_HELP };
static const cs_cli_option cs_studio_options[] = {
    [O_PORT] = {"port", 0, true},      [O_WEB] = {"web", 0, true}, [O_REMOTE] = {"allow-remote", 0, false},
    [O_MAXBODY] = {"max-body", 0, true}, [O_HELP] = {"help", 'h', false}, {NULL, 0, false},
};

/* studio-web beside the executable (/proc/self/exe). */
static void cs_studio_default_web(char *out, size_t n)
{
    char exe[PATH_MAX];
    if (!realpath("/proc/self/exe", exe)) {
        snprintf(out, n, "studio-web");
        return;
    }
    char *slash = strrchr(exe, '/');
    if (slash) *slash = 0;
    snprintf(out, n, "%s/studio-web", exe);
}

int cs_cmd_studio(int argc, char **argv)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "studio", argc, argv);
    cs_studio_def def = {.port = 8765, .max_body = 16u << 20};
    char web[PATH_MAX + 16];
    const char *value = NULL;
    int k, mb = 16;
    while ((k = cs_cli_next(&it, cs_studio_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == O_HELP) {
            fputs(cs_studio_help, stdout);
            return CS_EXIT_OK;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (def.input) return cs_cli_usage_error("studio", "unexpected argument '%s'", value);
            def.input = value;
        } else if (k == O_PORT) {
            if (!cs_cli_int("studio", "port", value, 0, 65535, &def.port)) return CS_EXIT_USAGE;
        } else if (k == O_MAXBODY) {
            if (!cs_cli_int("studio", "max-body", value, 1, 1024, &mb)) return CS_EXIT_USAGE;
        } else if (k == O_WEB) {
            def.web = value;
        } else if (k == O_REMOTE) {
            def.allow_remote = true;
        }
    }
    def.max_body = (size_t)mb << 20;
    if (!def.web) cs_studio_default_web(web, sizeof web), def.web = web;
    return cs_studio_serve(&def);
}
