/* cshell command-line tool: subcommand dispatch and the helpers every subcommand shares
 * (exit codes, error lines, strict option parsing). */
#define _XOPEN_SOURCE 700 /* realpath */
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "commands.h"

/* A subcommand: name, one-line summary, entry point (argv[0] is the subcommand name). */
typedef struct cs_cli_command {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv);
} cs_cli_command;

static const cs_cli_command cs_commands[] = {
    {"solve", "solve a rod scenario for its equilibrium (cshell.scenario/1 -> cshell.result/1)",
     cs_cmd_solve},
    {"deploy", "deploy a linkage by opening its joints (cshell.linkage/1, cshell.design/1 or OBJ -> outputs)",
     cs_cmd_deploy},
    {"analyze", "structural analysis of a deployed linkage under loads (cshell.linkage/1 + cshell.loads/1 -> outputs)",
     cs_cmd_analyze},
    {"layout", "laser-cutting files of a design's flat beams (cshell.design/1 -> SVG or DXF, CSV)",
     cs_cmd_layout},
    {"import", "a design from a curve network drawn in CAD (DXF or SVG -> cshell.design/1)", cs_cmd_import},
    {"optimize", "optimize a design to deploy onto a target surface (cshell.design/1 + OBJ/PLY -> outputs)",
     cs_cmd_optimize},
    {"generate", "a design from a topology family and edits (-> cshell.design/1, opening angles)",
     cs_cmd_generate},
    {"surface", "a target surface from a named shape (-> cshell.surface/1, OBJ mesh)", cs_cmd_surface},
    {"flatten", "planarization: a flat layout that deploys onto a target surface (cshell.surface/1 -> cshell.design/1)",
     cs_cmd_flatten},
    {"kit", "a kit of parts: designs rationalized into shared straight beams and corners (cshell.design/1 -> outputs)",
     cs_cmd_kit},
    {"inverse", "inverse design: flatten, design and optimize towards a surface (cshell.surface/1 or OBJ -> outputs)",
     cs_cmd_inverse},
    {"states", "the distinct stable equilibria of a linkage at one opening angle (-> linkages, summary)",
     cs_cmd_states},
    {"studio", "the interactive web studio on this machine (edit, deploy, plot, export in a browser)",
     cs_cmd_studio},
};

#define CS_NCOMMANDS (sizeof cs_commands / sizeof cs_commands[0])

static void cs_print_help(FILE *out)
{
    fprintf(out, "usage: cshell <command> [options]\n"
                 "       cshell <command> --help\n"
                 "       cshell --help | --version\n\n"
                 "Simulation, design and fabrication of C-shells (deployable gridshells of\n"
                 "elastic rods).\n\ncommands:\n");
    for (size_t k = 0; k < CS_NCOMMANDS; ++k)
        fprintf(out, "  %-8s %s\n", cs_commands[k].name, cs_commands[k].summary);
    fprintf(out,
            "\nexit codes:\n"
            "  0  success\n"
            "  1  solved, but an equilibrium is not stable (outputs written, warning printed)\n"
            "  2  usage error (unknown command or option, bad option value)\n"
            "  3  invalid input file (syntax, structure or values)\n"
            "  4  a file could not be read or written\n"
            "  5  the solver did not converge (outputs written, with the status)\n"
            "  6  internal error (out of memory, numerical breakdown, library failure)\n"
            "  7  inverse: the target surface is not reachable with the grid (planarization outputs written)\n\n"
            "Errors are one line on stderr: cshell: <file>: <field>: <problem>\n");
}

int main(int argc, char **argv)
{
    /* an interrupted run leaves no temporary file or staging directory (docs/cli.md) */
    if (cs_atomic_handle_signals(NULL) != CS_OK) cs_cli_error("warning: cannot install the signal handlers");
    if (argc < 2) {
        cs_cli_error("missing command: usage: cshell <command> [options] (see 'cshell --help')");
        return CS_EXIT_USAGE;
    }
    const char *cmd = argv[1];
    if (strcmp(cmd, "--version") == 0) {
        printf("cshell %s\n", cs_version());
        return CS_EXIT_OK;
    }
    if (strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
        cs_print_help(stdout);
        return CS_EXIT_OK;
    }
    for (size_t k = 0; k < CS_NCOMMANDS; ++k)
        if (strcmp(cmd, cs_commands[k].name) == 0) return cs_commands[k].run(argc - 1, argv + 1);
    if (cmd[0] == '-')
        cs_cli_error("unknown option '%s' (see 'cshell --help')", cmd);
    else
        cs_cli_error("unknown command '%s' (see 'cshell --help')", cmd);
    return CS_EXIT_USAGE;
}

/* ---------------------------------------------------------------------------------- */
/* Shared helpers (commands.h) */

int cs_cli_exit_code(cs_status st)
{
    switch (st) {
    case CS_OK: return CS_EXIT_OK;
    case CS_NOT_CONVERGED:
    case CS_STALLED:
    case CS_NOT_POSDEF: return CS_EXIT_NOT_CONVERGED;
    case CS_ERR_INVALID:
    case CS_ERR_PARSE: return CS_EXIT_INPUT;
    case CS_ERR_IO: return CS_EXIT_IO;
    case CS_ERR_NOMEM:
    case CS_ERR_NUMERIC:
    case CS_ERR_BACKEND: return CS_EXIT_INTERNAL;
    }
    return CS_EXIT_INTERNAL;
}

static void cs_cli_verror(const char *fmt, va_list ap)
{
    fputs("cshell: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
}

void cs_cli_error(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    cs_cli_verror(fmt, ap);
    va_end(ap);
}

int cs_cli_usage_error(const char *cmd, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    cs_cli_error("%s: %s (see 'cshell %s --help')", cmd, msg, cmd);
    return CS_EXIT_USAGE;
}

bool cs_cli_int(const char *cmd, const char *option, const char *arg, long lo, long hi, int *out)
{
    int64_t v = 0;
    if (!cs_parse_int64(arg, strlen(arg), lo, hi, &v)) {
        cs_cli_usage_error(cmd, "option '--%s': '%s' is not an integer in [%ld, %ld]", option, arg,
                           lo, hi);
        return false;
    }
    *out = (int)v;
    return true;
}

bool cs_cli_positive(const char *cmd, const char *option, const char *arg, double *out)
{
    double v = 0;
    if (!cs_parse_double(arg, strlen(arg), &v) || !(v > 0)) {
        cs_cli_usage_error(cmd, "option '--%s': '%s' is not a positive number", option, arg);
        return false;
    }
    *out = v;
    return true;
}

bool cs_cli_number(const char *cmd, const char *option, const char *arg, double lo, double hi, bool open,
                   double *out)
{
    double v = 0;
    if (!cs_parse_double(arg, strlen(arg), &v)) {
        cs_cli_usage_error(cmd, "option '--%s': '%s' is not a number", option, arg);
        return false;
    }
    if (open ? !(v > lo && v < hi) : !(v >= lo && v <= hi)) {
        if (isinf(hi))
            cs_cli_usage_error(cmd, "option '--%s': %s must be %s %g", option, arg, open ? ">" : ">=", lo);
        else
            cs_cli_usage_error(cmd, "option '--%s': %s is outside %s%g, %g%s", option, arg, open ? "(" : "[", lo, hi,
                               open ? ")" : "]");
        return false;
    }
    *out = v;
    return true;
}

/* path made comparable: its directory resolved (when it exists), then its name. */
static void cs_cli_normal_path(const char *path, char *out, size_t size)
{
    const char *slash = strrchr(path, '/');
    char dir[PATH_MAX], real[PATH_MAX];
    snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - path) + (slash == path) : 1, slash ? path : ".");
    snprintf(out, size, "%s/%s", realpath(dir, real) ? real : dir, slash ? slash + 1 : path);
}

static bool cs_cli_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (strcmp(a, b) == 0) return true;
    if (stat(a, &sa) == 0 && stat(b, &sb) == 0) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    char na[2 * PATH_MAX], nb[2 * PATH_MAX];
    cs_cli_normal_path(a, na, sizeof na);
    cs_cli_normal_path(b, nb, sizeof nb);
    return strcmp(na, nb) == 0;
}

bool cs_cli_ends_with(const char *path, const char *suffix)
{
    size_t n = strlen(path), m = strlen(suffix);
    return n > m && strcasecmp(path + n - m, suffix) == 0;
}


char *cs_cli_command_line(const char *cmd, int argc, char **argv, const char *const *skip)
{
    size_t n = strlen(cmd) + 16;
    for (int i = 1; i < argc; ++i) n += strlen(argv[i]) + 1;
    char *s = cs_malloc(n);
    if (!s) return NULL;
    snprintf(s, n, "cshell %s", cmd);
    for (int i = 1; i < argc; ++i) {
        const char *x = argv[i];
        bool drop = false, with_value = false;
        for (int k = 0; skip[k] && !drop; ++k) {
            size_t len = strlen(skip[k]);
            with_value = strcmp(x, skip[k]) == 0;
            drop = with_value || (strncmp(x, skip[k], len) == 0 && x[len] == '=');
        }
        if (drop) {
            i += with_value;
            continue;
        }
        strcat(s, " "), strcat(s, x);
    }
    return s;
}

void cs_cli_json_number(cs_atomic_file *f, cs_error *err, const char *key, double v, bool comma)
{
    if (isfinite(v)) cs_atomic_printf(f, err, "    \"%s\": %.17g%s\n", key, v, comma ? "," : "");
    else cs_atomic_printf(f, err, "    \"%s\": null%s\n", key, comma ? "," : "");
}

void cs_cli_json_string(cs_atomic_file *f, cs_error *err, const char *key, const char *v)
{
    cs_atomic_printf(f, err, "  \"%s\": \"", key);
    for (const char *c = v ? v : ""; *c; ++c) {
        if (*c == '"' || *c == '\\') cs_atomic_printf(f, err, "\\%c", *c);
        else if ((unsigned char)*c < 0x20) cs_atomic_printf(f, err, "\\u%04x", (unsigned char)*c);
        else cs_atomic_printf(f, err, "%c", *c);
    }
    cs_atomic_printf(f, err, "\",\n");
}

bool cs_cli_distinct(const char *cmd, int n, const cs_cli_file *files)
{
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            const cs_cli_file *a = &files[i], *b = &files[j];
            if (!a->path || !b->path || (!a->output && !b->output) || !strcmp(a->path, "-") || !strcmp(b->path, "-"))
                continue;
            if (!cs_cli_same_file(a->path, b->path)) continue;
            if (a->output && b->output)
                cs_cli_usage_error(cmd, "options '%s' and '%s' name the same file '%s'", a->label, b->label, b->path);
            else
                cs_cli_usage_error(cmd, "option '%s' would overwrite the %s '%s'", a->output ? a->label : b->label,
                                   a->output ? b->label : a->label, a->output ? b->path : a->path);
            return false;
        }
    return true;
}

void cs_cli_args_init(cs_cli_args *a, const char *cmd, int argc, char **argv)
{
    a->cmd = cmd;
    a->argc = argc;
    a->argv = argv;
    a->next = 1;
    a->only_positional = false;
    memset(a->seen, 0, sizeof a->seen);
}

/* Option of opts named by arg ("--name[=value]" or "-c"), or -1; *eq points after '='. */
static int cs_cli_match(const char *arg, const cs_cli_option *opts, const char **eq)
{
    *eq = NULL;
    if (arg[1] != '-') {
        for (int k = 0; opts[k].name; ++k)
            if (opts[k].short_name && arg[1] == opts[k].short_name && arg[2] == '\0') return k;
        return -1;
    }
    const char *name = arg + 2, *sep = strchr(name, '=');
    size_t len = sep ? (size_t)(sep - name) : strlen(name);
    for (int k = 0; opts[k].name; ++k)
        if (strlen(opts[k].name) == len && strncmp(opts[k].name, name, len) == 0) {
            *eq = sep ? sep + 1 : NULL;
            return k;
        }
    return -1;
}

int cs_cli_next(cs_cli_args *a, const cs_cli_option *opts, const char **value)
{
    *value = NULL;
    if (a->next >= a->argc) return CS_CLI_END;
    const char *arg = a->argv[a->next++];
    if (!a->only_positional && strcmp(arg, "--") == 0) {
        a->only_positional = true;
        return cs_cli_next(a, opts, value);
    }
    if (a->only_positional || arg[0] != '-' || arg[1] == '\0') {
        *value = arg;
        return CS_CLI_POSITIONAL;
    }
    const char *eq = NULL;
    int k = cs_cli_match(arg, opts, &eq);
    if (k < 0) {
        cs_cli_usage_error(a->cmd, "unknown option '%s'", arg);
        return CS_CLI_BAD;
    }
    if (!opts[k].has_value && eq) {
        cs_cli_usage_error(a->cmd, "option '--%s' takes no value", opts[k].name);
        return CS_CLI_BAD;
    }
    if (opts[k].has_value && !eq) {
        if (a->next >= a->argc) {
            cs_cli_usage_error(a->cmd, "option '%s' needs a value", arg);
            return CS_CLI_BAD;
        }
        eq = a->argv[a->next++];
    }
    CS_ASSERT(k < CS_CLI_MAX_OPTIONS);
    if (a->seen[k] && !opts[k].repeat) {
        cs_cli_usage_error(a->cmd, "option '--%s' given twice", opts[k].name);
        return CS_CLI_BAD;
    }
    a->seen[k] = true;
    if (opts[k].has_value && !*eq) {
        cs_cli_usage_error(a->cmd, "option '--%s': the value is empty", opts[k].name);
        return CS_CLI_BAD;
    }
    *value = eq;
    return k;
}
