/* The stages of `cshell flatten` and `cshell optimize` as functions, shared with `cshell inverse`
 * (cli/cmd_inverse.c), which runs them one after the other into one output directory
 * (docs/inverse.md). */
#ifndef CS_CLI_PIPELINE_H
#define CS_CLI_PIPELINE_H

#include "cshell/flatten.h"
#include "commands.h"

/* ---- flatten (cli/cmd_flatten.c) ---------------------------------------------------------- */

/* Options of `cshell flatten`, in the order of cs_flatten_options. */
enum { F_OUTPUT, F_REPORT, F_TOPOLOGY, F_ROWS, F_COLS, F_SHEAR, F_WLEN, F_WALPHA, F_WEQ, F_WBND, F_EPS, F_METHOD,
       F_MAXIT, F_TIME, F_FTOL, F_VERBOSE, F_YOUNG, F_POISSON, F_DENSITY, F_WIDTH, F_THICKNESS, F_K, F_EDGES,
       F_DSTEPS, F_NAME, F_DESC, F_HELP, F_COUNT };
/* The option table of `cshell flatten` (F_COUNT entries, then the NULL end). */
extern const cs_cli_option cs_flatten_options[];

typedef struct cs_flatten_args {
    const char *input, *output, *report, *name, *description;
    cs_planarize_def plan;
    cs_opt_def opt;
    double young_gpa, poisson, density, width_mm, thickness_mm;
    int k, edges, dsteps;
} cs_flatten_args;

/* The defaults of `cshell flatten` (the library's planarization and optimizer defaults, GFRP beams). */
cs_flatten_args cs_flatten_args_default(void);
/* Read option k (an F_* index) with value v; cmd names the command and name the option (NULL: its
 * name in cs_flatten_options) in usage errors. False (message printed) for a bad value. */
bool cs_flatten_option(const char *cmd, const char *name, cs_flatten_args *a, int k, const char *v);

/* A planarization and what it achieved (cshell/flatten.h), with the options it ran with. */
typedef struct cs_flatten_run {
    const cs_flatten_args *a;
    cs_flatten_result res;
} cs_flatten_run;

/* Planarize surface s (borrowed) with a's options (cs_flatten: the grid, the measures before, the
 * solve, the measures after, the layout, its opening angles and the admissibility check), its
 * progress lines printed to stderr prefixed "flatten: " (input names the surface in messages).
 * Returns an exit code (error printed); on CS_EXIT_OK r holds the layout. */
int cs_flatten_solve(cs_flatten_run *r, const cs_flatten_args *a, const cs_surface *s);
/* The exit code of a solved run: CS_EXIT_NOT_CONVERGED (warning printed) when the optimizer stalled
 * or failed evaluations, CS_EXIT_INTERNAL on an optimizer error, else CS_EXIT_OK. */
int cs_flatten_outcome(const cs_flatten_run *r);
/* Write the layout as a design to path (its description: "cshell CMD ARGS", the output options
 * left out); prints the design's summary line naming it shown (NULL: path). Returns an exit code
 * (error printed). */
int cs_flatten_write_design(const cs_flatten_run *r, const char *path, const char *shown, const char *cmd, int argc,
                            char **argv);
/* The planarization report (cshell.flatten-report/1, docs/formats.md) to path; design: the file
 * the layout was written to. */
cs_status cs_flatten_write_report(const cs_flatten_run *r, const char *path, const char *design, cs_error *err);
/* The target surface of path: a cshell.surface/1 file, or an OBJ triangle mesh with texture
 * coordinates (vt) read as a surface chart (cs_surface_from_mesh). NULL on error (printed; *code
 * its exit code). */
cs_surface *cs_flatten_load_surface(const char *path, int *code);
/* Free what a run holds (accepts a zeroed run). */
void cs_flatten_run_free(cs_flatten_run *r);

/* ---- optimize (cli/cmd_optimize.c) -------------------------------------------------------- */

/* Options of `cshell optimize`, in the order of cs_optimize_options. */
enum { O_OUTPUT, O_TARGET, O_ANGLE, O_FIX, O_MAXIT, O_TIME, O_FTOL, O_GTOL, O_XTOL, O_EQIT, O_RESUME, O_METHOD, O_WT, O_WF, O_WK,
       O_WB, O_MINANG, O_NOMIN, O_UP, O_DOWN, O_HVP, O_NOSYM, O_MAXSTRESS, O_HELP, O_COUNT };
/* The option table of `cshell optimize` (O_COUNT entries, then the NULL end). */
extern const cs_cli_option cs_optimize_options[];

typedef struct cs_optimize_args {
    const char *input, *target, *outdir;
    const char *label; /* the design's name in report.json and report.md (NULL: input) */
    double angle; /* degrees, NAN = default */
    bool fix_angle, resume, no_min_angle, hvp, no_symmetry;
    int max_iterations;
    int equilibrium_iterations; /* Newton budget of one trial equilibrium */
    double time_limit, ftol, gtol, xtol;
    cs_opt_method method;
    double w_target, w_fairness, w_curvature, boundary_weight, min_angle;
    double max_stress; /* fraction of the yield stress, 0 = no limit */
    int direction;
} cs_optimize_args;

/* The defaults of `cshell optimize` (the library's design-optimization defaults). */
cs_optimize_args cs_optimize_args_default(void);
/* Read option k (an O_* index) with value v; cmd names the command in usage errors. False (message
 * printed) for a bad value. */
bool cs_optimize_option(const char *cmd, int k, const char *v, cs_optimize_args *a);

/* The files `cshell optimize` writes into OUTDIR (CS_OPTIMIZE_NOUTPUTS names, then NULL). */
enum { CS_OPTIMIZE_NOUTPUTS = 18 };
extern const char *const cs_optimize_outputs[];

/* Run the design optimization of a->input towards a->target, or towards mesh when it is not NULL
 * (taken: destroyed here; a->target then only names it in messages and reports), and write its
 * outputs into out (opened by the caller with cs_optimize_outputs first among its names; committed
 * here on success, else left to the caller to abort; *out is nulled once committed). Returns an
 * exit code (error printed). */
int cs_optimize_execute(const cs_optimize_args *a, cs_trimesh *mesh, cs_atomic_dir **out);

#endif
