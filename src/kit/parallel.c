/* Designs of a kit optimization at once on the threads of one process (cshell/kit.h design note
 * "designs at once", docs/kit.md "Running on a cluster"): a job per design, each design on one
 * thread, the designs handed out in order from a shared counter. The solvers call BLAS (CHOLMOD's
 * supernodal factorization) and CHOLMOD's OpenMP loops: OpenBLAS and OpenMP are held at one thread
 * while the designs run, so that t designs use t cores and not t × cores. Both are looked up at run
 * time: the library does not link either by name (the BLAS is whichever libblas.so.3 is installed). */
#include <dlfcn.h>
#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

#include "kit_internal.h"

typedef void (*set_threads_fn)(int);
typedef int (*get_threads_fn)(void);

static pthread_once_t lookup_once = PTHREAD_ONCE_INIT;
static set_threads_fn blas_set, omp_set;
static get_threads_fn blas_get, omp_get;

static void lookup(void)
{
    void *self = dlopen(NULL, RTLD_LAZY);
    if (!self) return;
    /* (POSIX: a function pointer from dlsym is read through a void * lvalue) */
    *(void **)&blas_set = dlsym(self, "openblas_set_num_threads");
    *(void **)&blas_get = dlsym(self, "openblas_get_num_threads");
    *(void **)&omp_set = dlsym(self, "omp_set_num_threads");
    *(void **)&omp_get = dlsym(self, "omp_get_max_threads");
    if (!blas_get) blas_set = NULL;
    if (!omp_get) omp_set = NULL;
}

typedef struct par_run {
    csi_kit_job job;
    void *ctx;
    atomic_int next;
    int last;
    cs_status *st;
    cs_error *errs;
} par_run;

static void work(par_run *r)
{
    for (int k; (k = atomic_fetch_add(&r->next, 1)) < r->last;) {
        cs_error_clear(&r->errs[k]);
        r->st[k] = r->job(r->ctx, k, &r->errs[k]);
    }
}

static void *worker(void *arg)
{
    if (omp_set) omp_set(1); /* this thread's OpenMP teams (a per-thread setting) */
    work(arg);
    return NULL;
}

/* At most this many threads per process. */
enum { MAX_THREADS = 256 };

void csi_kit_parallel_run(int threads, int first, int last, csi_kit_job job, void *ctx, cs_status *st, cs_error *errs)
{
    CS_ASSERT(job && st && errs && threads >= 1 && first <= last);
    pthread_once(&lookup_once, lookup);
    par_run r = {.job = job, .ctx = ctx, .last = last, .st = st, .errs = errs};
    atomic_init(&r.next, first);
    int nt = threads < last - first ? threads : last - first, blas = blas_set ? blas_get() : 1;
    int omp = omp_set ? omp_get() : 1;
    if (nt > MAX_THREADS) nt = MAX_THREADS;
    if (blas_set && blas != 1) blas_set(1);
    if (omp_set && omp != 1) omp_set(1);
    pthread_t tid[MAX_THREADS];
    int started = 0;
    /* (a thread that cannot be started leaves its designs to the others) */
    while (started + 1 < nt && pthread_create(&tid[started], NULL, worker, &r) == 0) started++;
    work(&r);
    for (int i = 0; i < started; ++i) pthread_join(tid[i], NULL);
    if (blas_set && blas != 1) blas_set(blas);
    if (omp_set && omp != 1) omp_set(omp);
}

cs_status cs_kit_parallel_for(int threads, int n, cs_status (*fn)(void *ctx, int k, cs_error *err), void *ctx,
                              cs_error *err)
{
    CS_ASSERT(fn && n >= 0 && threads >= 1);
    cs_status *st = cs_malloc(sizeof(cs_status) * (size_t)(n + 1));
    cs_error *errs = cs_malloc(sizeof(cs_error) * (size_t)(n + 1));
    cs_status ret = st && errs ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (ret == CS_OK) csi_kit_parallel_run(threads, 0, n, fn, ctx, st, errs);
    for (int k = 0; k < n && ret == CS_OK; ++k)
        if (st[k] != CS_OK) {
            ret = st[k];
            if (err) *err = errs[k];
        }
    cs_free(st), cs_free(errs);
    return ret;
}

int csi_kit_parallel_first(int nd, int p, int nprocs) { return (int)((int64_t)p * nd / nprocs); }

void cs_kit_parallel_block(const cs_kit_parallel *par, int ndesigns, int rank, int *first, int *end)
{
    CS_ASSERT(par && first && end && ndesigns >= 0 && rank >= 0 && rank < par->nprocs);
    *first = csi_kit_parallel_first(ndesigns, rank, par->nprocs);
    *end = csi_kit_parallel_first(ndesigns, rank + 1, par->nprocs);
}

/* Doubles of a design's block ahead of its values: its status, then its message's bytes. */
#define HEAD (1 + (CS_ERROR_MSG_LEN + (int64_t)sizeof(double) - 1) / (int64_t)sizeof(double))

int64_t cs_kit_parallel_layout(int ndesigns, const int64_t *size, int64_t *off)
{
    CS_ASSERT(size && off && ndesigns >= 0);
    off[0] = 0;
    for (int k = 0; k < ndesigns; ++k) off[k + 1] = off[k] + HEAD + size[k];
    return off[ndesigns];
}

double *cs_kit_parallel_values(double *buf, const int64_t *off, int k) { return buf + off[k] + HEAD; }

typedef struct designs_run {
    cs_kit_design_fn fn;
    void *ctx;
    double *buf;
    const int64_t *off;
} designs_run;

static cs_status designs_job(void *ctx, int k, cs_error *err)
{
    designs_run *r = ctx;
    return r->fn(r->ctx, k, cs_kit_parallel_values(r->buf, r->off, k), err);
}

cs_status cs_kit_parallel_designs(const cs_kit_parallel *par, int ndesigns, cs_kit_design_fn fn, void *ctx, double *buf,
                                  const int64_t *off, cs_error *err)
{
    CS_ASSERT(par && fn && buf && off && ndesigns >= 0 && par->threads >= 1 && (par->nprocs <= 1 || par->gather));
    int first, end;
    cs_kit_parallel_block(par, ndesigns, par->rank, &first, &end);
    cs_status *st = cs_malloc(sizeof(cs_status) * (size_t)(ndesigns + 1));
    cs_error *errs = cs_malloc(sizeof(cs_error) * (size_t)(ndesigns + 1));
    if (!st || !errs) {
        cs_free(st), cs_free(errs);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    designs_run r = {fn, ctx, buf, off};
    csi_kit_parallel_run(par->threads, first, end, designs_job, &r, st, errs);
    for (int k = first; k < end; ++k) {
        double *b = buf + off[k];
        b[0] = (double)st[k];
        memset(b + 1, 0, sizeof(double) * (HEAD - 1));
        memcpy(b + 1, errs[k].message, CS_ERROR_MSG_LEN);
    }
    cs_free(st), cs_free(errs);
    if (par->nprocs > 1) {
        int64_t *count = cs_malloc(sizeof(int64_t) * 2 * (size_t)par->nprocs);
        if (!count) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        int64_t *displ = count + par->nprocs;
        for (int p = 0; p < par->nprocs; ++p) {
            int a, b;
            cs_kit_parallel_block(par, ndesigns, p, &a, &b);
            displ[p] = off[a], count[p] = off[b] - off[a];
        }
        cs_status gst = par->gather(par->ctx, buf, count, displ, err);
        cs_free(count);
        if (gst != CS_OK) return gst < 0 ? gst : CS_ERR_BACKEND;
    }
    for (int k = 0; k < ndesigns; ++k) {
        const double *b = buf + off[k];
        cs_status s = (cs_status)(int)b[0];
        if (s == CS_OK) continue;
        if (err) {
            err->status = s;
            memcpy(err->message, b + 1, CS_ERROR_MSG_LEN);
            err->message[CS_ERROR_MSG_LEN - 1] = 0;
        }
        return s;
    }
    return CS_OK;
}
