/* The processes of `cshell kit` under an MPI launcher (docs/kit.md "Running on a cluster"): MPI is
 * started only when the tool was launched by mpirun (or srun), so that `cshell` without it never
 * initializes MPI; the gather of the designs' results (cs_kit_parallel) is MPI_Allgatherv. Without
 * MPI at build time (no ompi-c for pkg-config) it is one process. */
#ifndef CS_CLI_KIT_MPI_H
#define CS_CLI_KIT_MPI_H

#include "cshell/kit.h"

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
/* Whether every process reached the same exit code (the largest of them is returned). */
int cs_cli_mpi_exit_code(const cs_cli_procs *p, int code);
/* End MPI if started. */
void cs_cli_mpi_stop(cs_cli_procs *p);

#endif
