/* Shared pieces of the benchmark program: one result per run, a report line per scene
 * with medians over the runs. */
#ifndef CS_BENCH_H
#define CS_BENCH_H

#include <stdbool.h>
#include <stdint.h>

#include "cshell/base.h"

typedef struct bench_result {
    double total, factor, assembly, energy; /* seconds */
    int iterations;                         /* Newton iterations (all steps) */
    int64_t nvars, factorizations;
    cs_status status;
} bench_result;

/* Print the table header. */
void bench_header(int reps);
/* Print one line: scene, size, medians of time, time per iteration and shares. */
void bench_report(const char *name, int64_t size, bench_result *runs, int reps);
/* Runs still to do after `done` runs: scenes whose first run exceeds 60 s run once only
 * (their line says so), to keep `make bench` within minutes. */
int bench_reps_left(const bench_result *runs, int done, int reps);
/* Does CS_BENCH_ONLY (unset: everything) select the scene of this name (substring match)? */
bool bench_selected(const char *name);
/* Deployment benchmarks (bench_linkage.c). */
void bench_linkages(int reps, bool quick);
/* Structural analysis of the 12 x 12 C-shell (bench_analysis.c): self-weight equilibrium and 6 modes. */
void bench_analysis(int reps);
/* Multistability search on an example design (bench_states.c). */
void bench_states(int reps);
/* Planarization benchmark (bench_planarize.c): a 10 × 10 dome, median of reps runs. */
void bench_planarize(int reps);
/* Design-optimization benchmark (bench_optimize.c): one run. */
void bench_optimize(bool quick);
/* Kit benchmark (bench_kit.c): stage 1 of the kit optimization on five designs, one run. */
void bench_kit(bool quick);

#endif
