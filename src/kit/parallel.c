/* Designs of a kit optimization at once on the threads of one process (cshell/kit.h design note
 * "designs at once", docs/kit.md "Running on a cluster"): a job per design, each design on one
 * thread, the designs handed out in order from a shared counter. The solvers call BLAS (CHOLMOD's
 * supernodal factorization) and CHOLMOD's OpenMP loops: OpenBLAS and OpenMP are held at one thread
 * while the designs run, so that t designs use t cores and not t × cores. Both are looked up at run
 * time: the library does not link either by name (the BLAS is whichever libblas.so.3 is installed). */
#include <dlfcn.h>
#include <pthread.h>
#include <stdatomic.h>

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
