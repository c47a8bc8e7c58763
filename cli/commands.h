/* The cshell tool's subcommands and the helpers they share (exit codes, error lines,
 * strict option values). Only the public API is used (cshell/cshell.h). */
#ifndef CS_CLI_COMMANDS_H
#define CS_CLI_COMMANDS_H

#include <stdbool.h>

#include "cshell/cshell.h"

/* Exit codes of every subcommand (documented in docs/cli.md and `cshell --help`). */
enum {
    CS_EXIT_OK = 0,            /* success */
    CS_EXIT_UNSTABLE = 1,      /* solved, but an equilibrium is not stable (outputs written) */
    CS_EXIT_USAGE = 2,         /* bad command line */
    CS_EXIT_INPUT = 3,         /* invalid input file (syntax, structure, values) */
    CS_EXIT_IO = 4,            /* a file could not be read or written */
    CS_EXIT_NOT_CONVERGED = 5, /* the solver did not converge (outputs written, with status) */
    CS_EXIT_INTERNAL = 6,      /* out of memory, numerical breakdown, backend failure */
    CS_EXIT_UNREACHABLE = 7    /* inverse design: the target surface is not reachable with the grid */
};

/* Exit code for a fatal library status (negative cs_status). */
int cs_cli_exit_code(cs_status st);
/* Print one line "cshell: <message>" to stderr. */
void cs_cli_error(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Report a usage error for command cmd ("cshell: cmd: ... (see 'cshell cmd --help')"); returns
 * CS_EXIT_USAGE. */
int cs_cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Whole-argument integer in [lo, hi]; false (message printed) otherwise. */
bool cs_cli_int(const char *cmd, const char *option, const char *arg, long lo, long hi, int *out);
/* Whole-argument finite number > 0; false (message printed) otherwise. */
bool cs_cli_positive(const char *cmd, const char *option, const char *arg, double *out);
/* Whole-argument finite number in [lo, hi] (open: in (lo, hi)); false (message printed) otherwise. */
bool cs_cli_number(const char *cmd, const char *option, const char *arg, double lo, double hi, bool open,
                   double *out);
/* --sheet WIDTHxHEIGHT (mm, both > 0) into def's sheet size; false (message printed) otherwise. */
bool cs_cli_sheet(const char *cmd, const char *arg, cs_cut_def *def);
/* One option of a subcommand: "--name", optional "-c", with or without a value. */
typedef struct cs_cli_option {
    const char *name; /* long name without the dashes */
    char short_name;  /* single letter, or 0 */
    bool has_value;   /* takes "--name VALUE", "--name=VALUE" or "-c VALUE" */
    bool repeat;      /* may be given more than once (else a second one is a usage error) */
} cs_cli_option;

enum { CS_CLI_MAX_OPTIONS = 64 };

/* Walk over a subcommand's arguments (argv[0] is the subcommand's name). */
typedef struct cs_cli_args {
    const char *cmd; /* subcommand name, for messages */
    int argc;
    char **argv;
    int next;             /* index of the next argument */
    bool only_positional; /* after "--" */
    bool seen[CS_CLI_MAX_OPTIONS]; /* options given so far */
} cs_cli_args;

/* A file named on the command line, for cs_cli_distinct. */
typedef struct cs_cli_file {
    const char *path;  /* NULL: not given (skipped) */
    const char *label; /* the option ("-o", "--png") or, for an input, what it is ("scenario") */
    bool output;
} cs_cli_file;

/* One member of a JSON report (the writers of report.json files): `    "key": v,` (comma: the ",";
 * %.17g, null when v is not finite). */
void cs_cli_json_number(cs_atomic_file *f, cs_error *err, const char *key, double v, bool comma);
/* One top-level string member `  "key": "v",` (quotes, backslashes and control characters escaped). */
void cs_cli_json_string(cs_atomic_file *f, cs_error *err, const char *key, const char *v);

/* "cshell <cmd> ARGS..." of argv[1..argc) without the options named in skip (NULL-terminated:
 * "-o", "--output", ...; given as "-o X", "--output X" or "--output=X"): the default description
 * of a written file (cs_free it; NULL when out of memory). */
char *cs_cli_command_line(const char *cmd, int argc, char **argv, const char *const *skip);

/* Does path end with suffix (".obj"), in any case, after at least one character? */
bool cs_cli_ends_with(const char *path, const char *suffix);

/* Usage error (false) when two of the n files are the same file (same name, same inode, or the
 * same name in the same directory) and at least one is an output; "-" (stdout) is skipped. */
bool cs_cli_distinct(const char *cmd, int n, const cs_cli_file *files);

enum { CS_CLI_END = -1, CS_CLI_POSITIONAL = -2, CS_CLI_BAD = -3 };

/* Start at argv[1]. */
void cs_cli_args_init(cs_cli_args *a, const char *cmd, int argc, char **argv);
/* Next item (opts ends with a NULL name): the index of the option found (its value in *value
 * when it has one), CS_CLI_POSITIONAL (*value = the argument; "-" and everything after "--"
 * are positional), CS_CLI_END, or CS_CLI_BAD after printing a usage error (unknown option,
 * missing, empty or unexpected value, an option given twice that does not repeat). */
int cs_cli_next(cs_cli_args *a, const cs_cli_option *opts, const char **value);

/* A progress line that updates in place on a terminal (stderr a TTY, TERM not "dumb") while a
 * long step runs; nothing when stderr is a file or a pipe (cli/progress.c). */
typedef struct cs_cli_progress {
    bool tty;         /* stderr is a terminal */
    bool shown;       /* a progress line is on screen */
    double last;      /* when it was last drawn (cs_clock_seconds) */
    char prefix[96];  /* what runs, e.g. "deploy: step 3/40" */
} cs_cli_progress;

/* A progress line for stderr, quiet unless it is a terminal. */
void cs_cli_progress_init(cs_cli_progress *p);
/* What the next updates are about (printf format). */
void cs_cli_progress_prefix(cs_cli_progress *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A cs_newton_def iteration callback (ctx: a cs_cli_progress): "<prefix>: Newton iteration N,
 * |g| G", redrawn at most ten times a second. */
void cs_cli_progress_newton(void *ctx, int iteration, double energy, double grad_norm);
/* Erase the progress line (before a regular line is printed). */
void cs_cli_progress_clear(cs_cli_progress *p);

/* `cshell solve`: solve a rod scenario. */
int cs_cmd_solve(int argc, char **argv);
/* `cshell deploy`: deploy a linkage (cli/cmd_deploy.c). */
int cs_cmd_deploy(int argc, char **argv);
/* `cshell states`: the distinct stable equilibria of a linkage at one angle (cli/cmd_states.c). */
int cs_cmd_states(int argc, char **argv);
/* `cshell layout`: laser-cutting files of a design's flat beams (cli/cmd_layout.c). */
int cs_cmd_layout(int argc, char **argv);
/* `cshell import`: a design from a drawn curve network (cli/cmd_import.c). */
int cs_cmd_import(int argc, char **argv);
/* `cshell optimize`: design optimization towards a target (cli/cmd_optimize.c). */
int cs_cmd_optimize(int argc, char **argv);
/* `cshell generate`: a design from a topology family and edits (cli/cmd_generate.c). */
int cs_cmd_generate(int argc, char **argv);
/* `cshell flatten`: planarization of a target surface into a design (cli/cmd_flatten.c). */
int cs_cmd_flatten(int argc, char **argv);
/* `cshell kit`: a kit of parts for a set of designs (cli/cmd_kit.c). */
int cs_cmd_kit(int argc, char **argv);
/* `cshell analyze`: structural analysis of a deployed linkage under loads (cli/cmd_analyze.c). */
int cs_cmd_analyze(int argc, char **argv);
/* `cshell inverse`: planarization, spline design and design optimization towards a surface
 * (cli/cmd_inverse.c). */
int cs_cmd_inverse(int argc, char **argv);
/* `cshell surface`: a target surface from a named shape, or a surface file exported (cli/cmd_surface.c). */
int cs_cmd_surface(int argc, char **argv);
/* `cshell studio`: the interactive web studio (cli/cmd_studio.c, studio/). */
int cs_cmd_studio(int argc, char **argv);

#endif
