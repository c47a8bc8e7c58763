/* The processes of `cshell kit` under an MPI launcher (docs/kit.md "Running on a cluster"): MPI is
 * started only when the tool was launched by mpirun (or srun), so that `cshell` without it never
 * initializes MPI; the gather of the designs' results (cs_kit_parallel) is MPI_Allgatherv. Without
 * MPI at build time (no ompi-c for pkg-config) it is one process. */
#ifndef CS_CLI_KIT_MPI_H
#define CS_CLI_KIT_MPI_H

#include "cshell/kit.h"
#include "kit_common.h"

/* This process among the kit's processes. */
typedef struct cs_cli_procs {
    int rank, nprocs;
    int local; /* processes on this node (those sharing its cores) */
    bool mpi;  /* MPI was started (cs_cli_mpi_stop ends it) */
} cs_cli_procs;

/* Start MPI when launched by an MPI launcher (else one process, 0 of 1); false (message printed)
 * when MPI does not start. */
bool cs_cli_mpi_start(int *argc, char ***argv, cs_cli_procs *p);
/* Fill par's processes and gather from p. */
void cs_cli_mpi_parallel(const cs_cli_procs *p, cs_kit_parallel *par);
/* This process's block of ndesigns designs, [*first, *end) (the stages' split, cs_kit_parallel_block). */
void cs_cli_mpi_block(const cs_cli_procs *p, int ndesigns, int *first, int *end);

/* Every design's numbers after cs_cli_mpi_designs (cs_cli_mpi_values reads them). */
typedef struct cs_cli_shared {
    double *buf;
    int64_t off[CS_CLI_KIT_MAX_DESIGNS + 1];
} cs_cli_shared;

/* fn(ctx, k, values, err) for this process's designs on up to threads threads, size[k] numbers each,
 * then every design's numbers on every process (MPI_Allgatherv; sh->buf allocated, cs_cli_shared_free
 * frees it); the first failing design's status and message, alike on every process. */
cs_status cs_cli_mpi_designs(const cs_cli_procs *p, int threads, int ndesigns, const int64_t *size, cs_kit_design_fn fn,
                             void *ctx, cs_cli_shared *sh, cs_error *err);
/* Design k's numbers. */
const double *cs_cli_mpi_values(const cs_cli_shared *sh, int k);
/* Free sh's numbers. */
void cs_cli_shared_free(cs_cli_shared *sh);
/* Design r's linkage on this process at the state the process that rebuilt it reached: r's rest
 * parameters at q, then snap set to that process's snapshot numbers v (n of them) and restored, the
 * geometry from its state (a snapshot holds no more). */
cs_status cs_cli_mpi_take_state(cs_kit_rational *r, const double *q, cs_linkage_snapshot *snap, const double *v,
                                int64_t n, cs_error *err);
/* --verbose: this process's line, its designs [first, end) of nd (their files in names) with their
 * equilibrium solves in the set-up (setup[i]) and in all (solves[i]) and the wall time of their
 * set-up and rebuild (seconds[i][0], [1]); "no designs" when its block is empty. */
void cs_cli_mpi_process_line(const cs_cli_procs *p, int first, int end, int nd, const char *const *names,
                             const int64_t *setup, const int64_t *solves, const double (*seconds)[2]);
/* Whether every process reached the same exit code (the largest of them is returned). */
int cs_cli_mpi_exit_code(const cs_cli_procs *p, int code);
/* End MPI if started. */
void cs_cli_mpi_stop(cs_cli_procs *p);

#endif
