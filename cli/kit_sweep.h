/* `cshell kit --sweep M1,M2,...` (kit_sweep.c; docs/kit.md "Sweeping the number of parts", thesis
 * Fig. 5.14): the kit computed for each count of linear parts, each into OUTDIR/parts<M>/, with one
 * row per count in OUTDIR/sweep.csv and the trade-off drawn in OUTDIR/sweep.png. */
#ifndef CS_CLI_KIT_SWEEP_H
#define CS_CLI_KIT_SWEEP_H

#include "cshell/cshell.h"
#include "kit_stages.h"

/* The most counts of one sweep. */
enum { CS_CLI_KIT_SWEEP_MAX = 64 };

/* One kit of the sweep, as its outputs give it (kit.json and report.json). */
typedef struct cs_cli_kit_sweep_row {
    int parts[CS_KIT_NKINDS];     /* linear, end and angular parts asked for */
    int64_t pieces;               /* elements to make (kit.json "reuse") */
    double F_start, F_kit;        /* Σ F over the designs at the start and from the kit (report.json
                                     "initial" and "final"); NAN without a stage or a measure missing */
    double max_deviation, mean_deviation; /* over the designs, kit.json's "deviation" */
    double mean_jaccard;          /* kit.json "reuse" */
    int64_t iterations[2];        /* of stage 1 and 2 */
    double seconds;               /* wall clock of the count */
    int code;                     /* its exit code: 0, CS_EXIT_UNSTABLE or CS_EXIT_NOT_CONVERGED */
} cs_cli_kit_sweep_row;

/* What the sweep runs: the designs' linear elements (-1 with err set when they do not load), and
 * one kit of linear_parts into dir (its exit code; row filled when the outputs were written). */
typedef struct cs_cli_kit_sweep_def {
    const char *list;   /* --sweep's value */
    const char *output; /* -o: the sweep's directory (created; kept, its parts<M>/ replaced) */
    bool resume;        /* --resume: keep the counts sweep.csv has and whose parts<M>/kit.json exists */
    bool writer;        /* this process writes sweep.csv and sweep.png (rank 0 under mpirun) */
    int end_parts, angular_parts;
    int64_t (*linear_elements)(void *ctx, cs_error *err);
    int (*run)(void *ctx, int linear_parts, const char *dir, cs_cli_kit_sweep_row *row);
    void *ctx;
} cs_cli_kit_sweep_def;

/* A kit's row of the sweep from its run, the outputs written, for designs of any structure family:
 * the parts and pieces of pr over the elements el (design i's n[i] from el0[i]), Σ F at the start
 * and from the kit as the stages s measured them (NAN unless optimized), the designs' deviations
 * as their kit.json gives them, and the iterations of the stages asked for. */
void cs_cli_kit_sweep_fill(cs_cli_kit_sweep_row *row, const cs_cli_kit_stages *s, bool optimized,
                           const int iterations[2], const cs_kit_projection *pr, const cs_kit_element *el, int64_t nel,
                           int nd, const int64_t *el0, const int64_t *n, const double *deviation);
/* The option checks of --sweep and --resume against the others given (a usage error printed and
 * CS_EXIT_USAGE, else CS_EXIT_OK). */
int cs_cli_kit_sweep_check(const char *list, bool resume, bool linear_given, bool project);
/* Check, before any computation, that the sweep can write its outputs (def's list, output, resume,
 * end and angular parts): its directory creatable, or a directory in which sweep.csv and sweep.png
 * can be written and every parts<M>/ that --resume does not keep can be replaced
 * (cs_atomic_dir_check). An exit code, the error printed (usage errors as cs_cli_kit_sweep's). */
int cs_cli_kit_sweep_outputs(const cs_cli_kit_sweep_def *def);
/* Run the sweep: the list checked (usage errors: empty, not an integer, < 1, repeated, more linear
 * parts than the designs have linear elements), then every count not kept by --resume in increasing
 * order, sweep.csv and sweep.png rewritten after each; stops at the first count that fails without
 * outputs. The exit code: the first failure's, else 1 or 5 as the kits', else 0. */
int cs_cli_kit_sweep(const cs_cli_kit_sweep_def *def);

#endif
