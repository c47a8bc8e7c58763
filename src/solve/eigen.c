/* Lowest eigenpairs by shift-invert Lanczos: ARPACK's dsaupd / dseupd in mode 3 (see
 * include/cshell/eigen.h; ARPACK Users' Guide, §3.2.3 "shift-invert mode" and the dsaupd
 * reverse-communication protocol).
 *
 * Mode 3 for A x = λ M x: OP = (A − σM)⁻¹ M, B = M (bmat 'G'); for the standard problem
 * OP = (A − σI)⁻¹, B = I (bmat 'I'). dseupd maps the Ritz values ν of OP back to λ = σ + 1/ν.
 * The starting vector is a fixed irregular sequence (info = 1), so that results do not depend
 * on the order of earlier solves in the process (ARPACK's own random start keeps its seed). */
#include "cshell/eigen.h"

#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include <arpack/arpack.h>

/* ARPACK keeps its iteration state in Fortran SAVE variables (dsaupd, dsaup2, dsaitr), so one
 * process runs one Lanczos iteration at a time: threads that deploy designs at once (docs/kit.md
 * "Running on a cluster") take turns here. */
static pthread_mutex_t arpack_lock = PTHREAD_MUTEX_INITIALIZER;

struct cs_eigen {
    cs_eigen_def def;
    cs_cholesky *chol;
    int64_t n, nnz;     /* analyzed pattern, with a copy of it to recognise the next one */
    int64_t *colptr, *rowind;
};

cs_eigen_def cs_eigen_def_default(void)
{
    return (cs_eigen_def){.ncv = 0,
                          .tol = 1e-12,
                          .max_restarts = 500,
                          .shift_initial = 1e-8,
                          .shift_growth = 4.0,
                          .max_shifts = 80,
                          .cancel = NULL,
                          .cancel_ctx = NULL};
}

static cs_status check_def(const cs_eigen_def *d, cs_error *err)
{
    if (d->ncv < 0) return cs_error_set(err, CS_ERR_INVALID, "eigen: def.ncv = %d must be >= 0", d->ncv);
    if (!(isfinite(d->tol) && d->tol >= 0))
        return cs_error_set(err, CS_ERR_INVALID, "eigen: def.tol = %g must be finite and >= 0", d->tol);
    if (d->max_restarts < 1)
        return cs_error_set(err, CS_ERR_INVALID, "eigen: def.max_restarts = %d must be >= 1", d->max_restarts);
    if (!(isfinite(d->shift_initial) && d->shift_initial > 0))
        return cs_error_set(err, CS_ERR_INVALID, "eigen: def.shift_initial = %g must be finite and > 0",
                            d->shift_initial);
    if (!(isfinite(d->shift_growth) && d->shift_growth > 1))
        return cs_error_set(err, CS_ERR_INVALID, "eigen: def.shift_growth = %g must be finite and > 1",
                            d->shift_growth);
    if (d->max_shifts < 1) return cs_error_set(err, CS_ERR_INVALID, "eigen: def.max_shifts = %d must be >= 1", d->max_shifts);
    return CS_OK;
}

cs_eigen *cs_eigen_create(const cs_eigen_def *def, cs_error *err)
{
    cs_eigen_def d = def ? *def : cs_eigen_def_default();
    if (check_def(&d, err) != CS_OK) return NULL;
    cs_eigen *e = cs_calloc(1, sizeof *e);
    if (!e) {
        cs_error_set(err, CS_ERR_NOMEM, "eigen: cannot allocate the solver");
        return NULL;
    }
    e->def = d;
    cs_cholesky_def cdef = cs_cholesky_def_default();
    e->chol = cs_cholesky_create(&cdef, err);
    if (!e->chol) cs_eigen_destroy(&e);
    return e;
}

void cs_eigen_destroy(cs_eigen **e)
{
    if (!e || !*e) return;
    cs_cholesky_destroy(&(*e)->chol);
    cs_free((*e)->colptr);
    cs_free((*e)->rowind);
    cs_free(*e);
    *e = NULL;
}

/* Analyze a's pattern unless it is the one analyzed last. */
static cs_status ensure_pattern(cs_eigen *e, const cs_sparse *a, cs_error *err)
{
    if (e->colptr && e->n == a->n && e->nnz == a->nnz &&
        !memcmp(e->colptr, a->colptr, (size_t)(a->n + 1) * sizeof *a->colptr) &&
        !memcmp(e->rowind, a->rowind, (size_t)a->nnz * sizeof *a->rowind))
        return CS_OK;
    cs_free(e->colptr), cs_free(e->rowind);
    e->colptr = cs_malloc((size_t)(a->n + 1) * sizeof *e->colptr);
    e->rowind = cs_malloc((size_t)(a->nnz > 0 ? a->nnz : 1) * sizeof *e->rowind);
    e->n = e->nnz = 0;
    if (!e->colptr || !e->rowind) {
        cs_free(e->colptr), cs_free(e->rowind);
        e->colptr = e->rowind = NULL;
        return cs_error_set(err, CS_ERR_NOMEM, "eigen: cannot allocate the pattern copy");
    }
    cs_status st = cs_cholesky_analyze(e->chol, a, err);
    if (st != CS_OK) {
        cs_free(e->colptr), cs_free(e->rowind);
        e->colptr = e->rowind = NULL;
        return st;
    }
    memcpy(e->colptr, a->colptr, (size_t)(a->n + 1) * sizeof *a->colptr);
    memcpy(e->rowind, a->rowind, (size_t)a->nnz * sizeof *a->rowind);
    e->n = a->n, e->nnz = a->nnz;
    return CS_OK;
}

static cs_status check_args(const cs_sparse *a, const double *mass, int nev, const double *values, cs_error *err)
{
    if (!a || !values) return cs_error_set(err, CS_ERR_INVALID, "eigen: NULL matrix or values");
    if (a->n < 2 || a->n > INT_MAX)
        return cs_error_set(err, CS_ERR_INVALID, "eigen: dimension %lld outside [2, %d]", (long long)a->n, INT_MAX);
    if (nev < 1 || nev >= a->n)
        return cs_error_set(err, CS_ERR_INVALID, "eigen: nev = %d must be in [1, %lld)", nev, (long long)a->n);
    if (!cs_all_finite(a->values, (size_t)a->nnz))
        return cs_error_set(err, CS_ERR_INVALID, "eigen: the matrix has NaN or Inf entries");
    if (mass)
        for (int64_t i = 0; i < a->n; ++i)
            if (!(isfinite(mass[i]) && mass[i] > 0))
                return cs_error_set(err, CS_ERR_INVALID, "eigen: mass[%lld] = %g must be finite and > 0", (long long)i,
                                    mass[i]);
    return CS_OK;
}

/* Factor A + τM for the first τ = τ0 growth^k that makes it positive definite: σ = −τ lies below
 * every eigenvalue (header note). */
static cs_status factor_below(cs_eigen *e, const cs_sparse *a, const double *mass, cs_eigen_report *rep,
                              cs_error *err)
{
    double dsum = 0.0, msum = 0.0;
    for (int64_t j = 0; j < a->n; ++j) {
        int64_t p = cs_sparse_find(a, j, j);
        dsum += p >= 0 ? fabs(a->values[p]) : 0.0;
        msum += mass ? mass[j] : 1.0;
    }
    double tau = e->def.shift_initial * (dsum > 0 ? dsum / msum : 1.0);
    for (int k = 0; k <= e->def.max_shifts; ++k, tau *= e->def.shift_growth) {
        cs_status st = mass ? cs_cholesky_factor_diag(e->chol, a, tau, mass, err) : cs_cholesky_factor(e->chol, a, tau, err);
        ++rep->factorizations;
        if (st == CS_OK) {
            rep->shift = -tau;
            return CS_OK;
        }
        if (st != CS_NOT_POSDEF) return st;
    }
    return cs_error_set(err, CS_ERR_NUMERIC, "eigen: A + tau M still indefinite at tau = %g", tau / e->def.shift_growth);
}

/* ARPACK's workspace for n, ncv. */
typedef struct arpack_work {
    double *resid, *v, *workd, *workl, *d, *z, *tmp;
    a_int *select;
    a_int lworkl;
} arpack_work;

static void work_free(arpack_work *w)
{
    cs_free(w->resid), cs_free(w->v), cs_free(w->workd), cs_free(w->workl), cs_free(w->d), cs_free(w->z);
    cs_free(w->tmp), cs_free(w->select);
}

static cs_status work_alloc(arpack_work *w, int64_t n, int ncv, cs_error *err)
{
    memset(w, 0, sizeof *w);
    w->lworkl = ncv * (ncv + 8);
    w->resid = cs_malloc(sizeof(double) * (size_t)n);
    w->v = cs_malloc(sizeof(double) * (size_t)n * (size_t)ncv);
    w->z = cs_malloc(sizeof(double) * (size_t)n * (size_t)ncv);
    w->workd = cs_malloc(sizeof(double) * 3 * (size_t)n);
    w->workl = cs_malloc(sizeof(double) * (size_t)w->lworkl);
    w->d = cs_malloc(sizeof(double) * (size_t)ncv);
    w->tmp = cs_malloc(sizeof(double) * (size_t)n);
    w->select = cs_calloc((size_t)ncv, sizeof *w->select);
    if (!w->resid || !w->v || !w->z || !w->workd || !w->workl || !w->d || !w->tmp || !w->select) {
        work_free(w);
        return cs_error_set(err, CS_ERR_NOMEM, "eigen: cannot allocate the Lanczos workspace (n = %lld, ncv = %d)",
                            (long long)n, ncv);
    }
    /* a fixed, irregular start vector (file note) */
    for (int64_t i = 0; i < n; ++i) {
        double h = sin(12.9898 * (double)(i + 1)) * 43758.5453;
        w->resid[i] = h - floor(h) - 0.5;
    }
    return CS_OK;
}

/* y = (A − σM)⁻¹ x through the factorization (x and y in ARPACK's workd). */
static cs_status apply_inverse(cs_eigen *e, const double *x, double *y, cs_eigen_report *rep, cs_error *err)
{
    ++rep->solves;
    return cs_cholesky_solve(e->chol, x, y, err);
}

/* The reverse-communication loop of dsaupd. */
static cs_status lanczos(cs_eigen *e, int64_t n, const double *mass, int nev, int ncv, arpack_work *w, a_int *iparam,
                         a_int *ipntr, cs_eigen_report *rep, cs_error *err)
{
    const char *bmat = mass ? "G" : "I";
    a_int ido = 0, info = 1;
    for (;;) {
        dsaupd_c(&ido, bmat, (a_int)n, "LM", nev, e->def.tol, w->resid, ncv, w->v, (a_int)n, iparam, ipntr,
                 w->workd, w->workl, w->lworkl, &info);
        double *x = w->workd + ipntr[0] - 1, *y = w->workd + ipntr[1] - 1;
        cs_status st = CS_OK;
        if ((ido == -1 || ido == 1 || ido == 2) && e->def.cancel && e->def.cancel(e->def.cancel_ctx)) {
            rep->cancelled = true;
            return cs_error_set(err, CS_NOT_CONVERGED, "eigen: cancelled after %lld solves", (long long)rep->solves);
        }
        if (ido == -1 && mass) { /* y = OP x = (A − σM)⁻¹ M x */
            for (int64_t i = 0; i < n; ++i) w->tmp[i] = mass[i] * x[i];
            st = apply_inverse(e, w->tmp, y, rep, err);
        } else if (ido == 1 && mass) { /* M x is already at ipntr[2] */
            st = apply_inverse(e, w->workd + ipntr[2] - 1, y, rep, err);
        } else if (ido == -1 || ido == 1) {
            st = apply_inverse(e, x, y, rep, err);
        } else if (ido == 2) { /* y = M x */
            for (int64_t i = 0; i < n; ++i) y[i] = (mass ? mass[i] : 1.0) * x[i];
        } else {
            break;
        }
        if (st != CS_OK) return st;
    }
    rep->restarts = (int)iparam[2];
    rep->nconv = (int)iparam[4];
    if (info == 1 || info == 3 || rep->nconv < nev)
        return cs_error_set(err, CS_NOT_CONVERGED,
                            "eigen: %d of %d eigenpairs converged after %d restarts (ncv = %d, ARPACK info %d)",
                            rep->nconv, nev, rep->restarts, ncv, (int)info);
    if (info != 0) return cs_error_set(err, CS_ERR_BACKEND, "eigen: ARPACK dsaupd failed (info %d)", (int)info);
    return CS_OK;
}

/* values (and vectors) in ascending order from dseupd's d and z (ascending already in practice;
 * sorted here so that the contract does not rest on it): insertion sort, swapping columns. */
static void sorted_output(int64_t n, int nev, double *d, double *z, double *tmp, double *values, double *vectors)
{
    size_t col = sizeof(double) * (size_t)n;
    for (int i = 1; i < nev; ++i)
        for (int j = i; j > 0 && d[j] < d[j - 1]; --j) {
            double t = d[j];
            d[j] = d[j - 1], d[j - 1] = t;
            memcpy(tmp, z + (size_t)j * (size_t)n, col);
            memcpy(z + (size_t)j * (size_t)n, z + (size_t)(j - 1) * (size_t)n, col);
            memcpy(z + (size_t)(j - 1) * (size_t)n, tmp, col);
        }
    memcpy(values, d, sizeof(double) * (size_t)nev);
    if (vectors) memcpy(vectors, z, col * (size_t)nev);
}

cs_status cs_eigen_lowest(cs_eigen *e, const cs_sparse *a, const double *mass, int nev, double *values,
                          double *vectors, cs_eigen_report *report, cs_error *err)
{
    cs_error_clear(err);
    cs_eigen_report rep;
    memset(&rep, 0, sizeof rep);
    rep.shift = NAN;
    double t0 = cs_clock_seconds();
    if (!e) return cs_error_set(err, CS_ERR_INVALID, "eigen: NULL solver");
    cs_status st = check_args(a, mass, nev, values, err);
    if (st != CS_OK) return st;
    for (int k = 0; k < nev; ++k) values[k] = NAN;
    const int64_t n = a->n;
    int ncv = e->def.ncv > 0 ? e->def.ncv : (int)fmin((double)n, fmax(2.0 * nev + 1, nev + 16.0));
    if (ncv <= nev || ncv > n)
        return cs_error_set(err, CS_ERR_INVALID, "eigen: ncv = %d must be in (nev, n] = (%d, %lld]", ncv, nev,
                            (long long)n);
    arpack_work w;
    st = ensure_pattern(e, a, err);
    if (st == CS_OK) st = factor_below(e, a, mass, &rep, err);
    if (st == CS_OK) st = work_alloc(&w, n, ncv, err);
    if (st != CS_OK) goto out;
    a_int iparam[11] = {0}, ipntr[14] = {0};
    iparam[0] = 1;                    /* exact shifts */
    iparam[2] = e->def.max_restarts;  /* maximum number of restarts */
    iparam[3] = 1;                    /* block size */
    iparam[6] = 3;                    /* shift-invert mode */
    pthread_mutex_lock(&arpack_lock);
    st = lanczos(e, n, mass, nev, ncv, &w, iparam, ipntr, &rep, err);
    if (st == CS_OK) {
        a_int info = 0;
        dseupd_c(vectors ? 1 : 0, "A", w.select, w.d, w.z, (a_int)n, rep.shift, mass ? "G" : "I", (a_int)n, "LM", nev,
                 e->def.tol, w.resid, ncv, w.v, (a_int)n, iparam, ipntr, w.workd, w.workl, w.lworkl, &info);
        if (info != 0) st = cs_error_set(err, CS_ERR_BACKEND, "eigen: ARPACK dseupd failed (info %d)", (int)info);
        else sorted_output(n, nev, w.d, w.z, w.tmp, values, vectors);
    }
    pthread_mutex_unlock(&arpack_lock);
    work_free(&w);
out:
    rep.seconds = cs_clock_seconds() - t0;
    if (report) *report = rep;
    return st;
}
