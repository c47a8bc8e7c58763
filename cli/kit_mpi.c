/* `cshell kit` on several processes (cli/kit_mpi.h; docs/kit.md "Running on a cluster"). Every
 * process reads every design and runs the same optimizer; each evaluates its group of designs and
 * MPI_Allgatherv gives every process every design's results, added in design order by the library
 * (cshell/kit.h design note "designs at once"), so that all processes take the same path and rank
 * 0 writes the outputs. Only the main thread calls MPI (MPI_THREAD_FUNNELED): the designs' threads
 * never do. The calls go to the PMPI_ entry points: the sequential MUMPS that Ipopt links into the
 * tool defines MPI_Init, MPI_Comm_rank and MPI_Finalize stubs of its own (rank 0, no-op), which come
 * first in the symbol search; Open MPI's PMPI_ names are only its own. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"
#include "kit_mpi.h"

#ifdef CS_HAVE_MPI
#include <mpi.h>

/* Launched by an MPI launcher: Open MPI's mpirun, PMIx or PMI (srun). A plain `cshell kit` then
 * never initializes MPI (no singleton start-up). */
static bool launched(void)
{
    return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMIX_RANK") || getenv("PMI_RANK") || getenv("PMI_SIZE");
}

bool cs_cli_mpi_start(int *argc, char ***argv, cs_cli_procs *p)
{
    *p = (cs_cli_procs){0, 1, 1, false};
    if (!launched()) return true;
    int provided = 0;
    if (PMPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
        cs_cli_error("kit: MPI did not start");
        return false;
    }
    p->mpi = true;
    PMPI_Comm_rank(MPI_COMM_WORLD, &p->rank);
    PMPI_Comm_size(MPI_COMM_WORLD, &p->nprocs);
    MPI_Comm node;
    if (PMPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
        PMPI_Comm_size(node, &p->local);
        PMPI_Comm_free(&node);
    }
    return true;
}

static cs_status gather(void *ctx, double *buf, const int64_t *count, const int64_t *displ, cs_error *err)
{
    const cs_cli_procs *p = ctx;
    int *c = cs_malloc(sizeof(int) * 2 * (size_t)p->nprocs), *d = c ? c + p->nprocs : NULL;
    if (!c) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = CS_OK;
    for (int i = 0; i < p->nprocs && st == CS_OK; ++i) {
        if (count[i] > INT_MAX || displ[i] > INT_MAX)
            st = cs_error_set(err, CS_ERR_INVALID, "kit: MPI: more values than one gather sends");
        else c[i] = (int)count[i], d[i] = (int)displ[i];
    }
    if (st == CS_OK &&
        PMPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, buf, c, d, MPI_DOUBLE, MPI_COMM_WORLD) != MPI_SUCCESS)
        st = cs_error_set(err, CS_ERR_BACKEND, "kit: MPI_Allgatherv failed");
    cs_free(c);
    return st;
}

int cs_cli_mpi_exit_code(const cs_cli_procs *p, int code)
{
    int all = code;
    if (p->mpi) PMPI_Allreduce(&code, &all, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    return all;
}

void cs_cli_mpi_stop(cs_cli_procs *p)
{
    if (p->mpi) PMPI_Finalize();
    p->mpi = false;
}

#else

bool cs_cli_mpi_start(int *argc, char ***argv, cs_cli_procs *p)
{
    (void)argc, (void)argv;
    *p = (cs_cli_procs){0, 1, 1, false};
    return true;
}

static cs_status gather(void *ctx, double *buf, const int64_t *count, const int64_t *displ, cs_error *err)
{
    (void)ctx, (void)buf, (void)count, (void)displ;
    return cs_error_set(err, CS_ERR_INVALID, "kit: built without MPI");
}

int cs_cli_mpi_exit_code(const cs_cli_procs *p, int code)
{
    (void)p;
    return code;
}

void cs_cli_mpi_stop(cs_cli_procs *p) { p->mpi = false; }

#endif

void cs_cli_mpi_parallel(const cs_cli_procs *p, cs_kit_parallel *par)
{
    par->rank = p->rank, par->nprocs = p->nprocs;
    par->gather = p->nprocs > 1 ? gather : NULL;
    par->ctx = (void *)p;
}

void cs_cli_mpi_block(const cs_cli_procs *p, int ndesigns, int *first, int *end)
{
    cs_kit_parallel par = {0};
    cs_cli_mpi_parallel(p, &par);
    cs_kit_parallel_block(&par, ndesigns, p->rank, first, end);
}

cs_status cs_cli_mpi_designs(const cs_cli_procs *p, int threads, int ndesigns, const int64_t *size, cs_kit_design_fn fn,
                             void *ctx, cs_cli_shared *sh, cs_error *err)
{
    cs_kit_parallel par = {0};
    cs_cli_mpi_parallel(p, &par);
    par.threads = threads;
    int64_t n = cs_kit_parallel_layout(ndesigns, size, sh->off);
    cs_free(sh->buf);
    if (!(sh->buf = cs_calloc((size_t)n + 1, sizeof(double)))) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    return cs_kit_parallel_designs(&par, ndesigns, fn, ctx, sh->buf, sh->off, err);
}

cs_status cs_cli_mpi_take_state(cs_kit_rational *r, const double *q, cs_linkage_snapshot *snap, const double *v,
                                int64_t n, cs_error *err)
{
    cs_status st = cs_kit_rational_set(r, q, err);
    if (st == CS_OK) st = cs_linkage_snapshot_set_data(snap, v, n, err);
    if (st != CS_OK) return st;
    cs_linkage *lk = cs_kit_rational_linkage(r);
    cs_linkage_snapshot_restore(snap, lk);
    int64_t nv = cs_linkage_nvars(lk);
    double *x = cs_malloc(sizeof(double) * (size_t)nv);
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    memcpy(x, cs_linkage_state(lk), sizeof(double) * (size_t)nv);
    st = cs_linkage_set_state(lk, x, err);
    cs_free(x);
    return st;
}

void cs_cli_mpi_process_line(const cs_cli_procs *p, int first, int end, int nd, const char *const *names,
                             const int64_t *setup, const int64_t *solves, const double (*seconds)[2])
{
    if (first == end) {
        fprintf(stderr, "kit: process %d of %d: no designs of %d here\n", p->rank, p->nprocs, nd);
        return;
    }
    char list[1024] = "";
    size_t len = 0;
    int64_t set = 0, all = 0;
    double sec[2] = {0, 0};
    for (int i = first; i < end; ++i) {
        int n = snprintf(list + len, sizeof list - len, "%s%s", i > first ? ", " : "", names[i]);
        len = n < 0 || len + (size_t)n >= sizeof list ? sizeof list - 1 : len + (size_t)n;
        set += setup[i], all += solves[i], sec[0] += seconds[i][0], sec[1] += seconds[i][1];
    }
    fprintf(stderr, "kit: process %d of %d: designs %d..%d of %d set up and rebuilt here (%s); %lld equilibrium solves "
            "in the set-up, %lld in the stages; set-up %.3g s, rebuild %.3g s (the designs' jobs)\n", p->rank, p->nprocs,
            first + 1, end, nd, list, (long long)set, (long long)(all - set), sec[0], sec[1]);
}

const double *cs_cli_mpi_values(const cs_cli_shared *sh, int k) { return cs_kit_parallel_values(sh->buf, sh->off, k); }

void cs_cli_shared_free(cs_cli_shared *sh)
{
    cs_free(sh->buf);
    sh->buf = NULL;
}
