/* Sparse Cholesky factorization through CHOLMOD (see include/cshell/sparse.h).
 *
 * One cholmod_common per object (no global state, so independent solvers can live
 * side by side). The cs_sparse arrays are wrapped in a cholmod_sparse header without
 * copying: same layout (upper triangle, CSC, sorted, 64-bit indices, stype = 1).
 * The symbolic analysis (ordering, elimination tree, supernodes) is computed once per
 * pattern; every cs_cholesky_factor only redoes the numeric part. The matrix is handed to
 * CHOLMOD already permuted by the fill-reducing ordering (P A Pᵀ, analyzed in natural
 * order): otherwise every numeric factorization starts with two permuted transposes of A,
 * which cost 20% of the factorization time of a 5,810-variable linkage Hessian. Non-positive-
 * definiteness is an expected outcome for a Newton solver (CHOLMOD_NOT_POSDEF with
 * L->minor < n), so it is returned as a warning and CHOLMOD never prints. */
#include "cshell/sparse.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cholmod.h>

struct cs_cholesky {
    cholmod_common cm;
    cholmod_factor *L;     /* symbolic analysis of P A Pᵀ, then the last numeric factor */
    cholmod_dense *X, *Y, *E; /* cholmod_l_solve2 workspace, reused across solves */
    int64_t n, nnz;        /* dimension and stored entries of the analyzed pattern */
    int64_t *perm;         /* n: row k of P A Pᵀ is row perm[k] of A */
    int64_t *slot;         /* nnz: position of each stored entry of A in P A Pᵀ */
    cs_sparse *pa;         /* pattern and values of P A Pᵀ (upper triangle) */
    double *pb;            /* n: permuted right-hand side */
    double *shifted;       /* nnz values of A + shift*diag(d) (cs_cholesky_factor_diag) */
    bool factored;         /* the last numeric factorization succeeded */
    double seconds;        /* time in numeric factorizations */
    int64_t count;         /* numeric factorizations */
};

cs_cholesky_def cs_cholesky_def_default(void)
{
    return (cs_cholesky_def){.automatic = true, .supernodal = true, .ordering = 0};
}

/* Apply the options to the CHOLMOD context. */
static void configure(cholmod_common *cm, const cs_cholesky_def *def)
{
    cm->print = 0;   /* no printing from a library: statuses are reported through cs_error */
    cm->supernodal = def->automatic ? CHOLMOD_AUTO : def->supernodal ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    /* CHOLMOD's switch to supernodal at flops/nnz(L) >= 40 is too early for rod networks:
     * their supernodes are small, and simplicial factors measured 2.3x faster on a 14,886-
     * variable linkage (ratio 55) and 1.15x faster on a 104,873-variable one (ratio 144). */
    cm->supernodal_switch = 200;
    cm->final_ll = 1; /* LL' also in simplicial mode: LDL' would not flag negative pivots */
    cm->quick_return_if_not_posdef = 1; /* a Newton shift loop only needs the verdict */
    if (def->ordering == 1) {
        cm->nmethods = 1;
        cm->method[0].ordering = CHOLMOD_AMD;
        cm->postorder = 1;
    }
}

cs_cholesky *cs_cholesky_create(const cs_cholesky_def *def, cs_error *err)
{
    cs_cholesky_def d = def ? *def : cs_cholesky_def_default();
    if (d.ordering != 0 && d.ordering != 1) {
        cs_error_set(err, CS_ERR_INVALID, "cholesky: def.ordering = %d must be 0 or 1", d.ordering);
        return NULL;
    }
    cs_cholesky *c = cs_calloc(1, sizeof *c);
    if (!c) {
        cs_error_set(err, CS_ERR_NOMEM, "cholesky: cannot allocate the factorization object");
        return NULL;
    }
    if (!cholmod_l_start(&c->cm)) {
        cs_free(c);
        cs_error_set(err, CS_ERR_BACKEND, "cholesky: cholmod_l_start failed");
        return NULL;
    }
    configure(&c->cm, &d);
    return c;
}

void cs_cholesky_destroy(cs_cholesky **c)
{
    if (!c || !*c) return;
    cs_cholesky *s = *c;
    cholmod_l_free_factor(&s->L, &s->cm);
    cholmod_l_free_dense(&s->X, &s->cm);
    cholmod_l_free_dense(&s->Y, &s->cm);
    cholmod_l_free_dense(&s->E, &s->cm);
    cholmod_l_finish(&s->cm);
    cs_free(s->perm);
    cs_free(s->slot);
    cs_sparse_destroy(&s->pa);
    cs_free(s->pb);
    cs_free(s->shifted);
    cs_free(s);
    *c = NULL;
}

/* A cholmod_sparse header over a's pattern and the given values (no copy; CHOLMOD
 * only reads A in analyze and factorize, hence the casts). */
static cholmod_sparse wrap(const cs_sparse *a, const double *values)
{
    cholmod_sparse A;
    memset(&A, 0, sizeof A);
    A.nrow = A.ncol = (size_t)a->n;
    A.nzmax = (size_t)a->nnz;
    A.p = (void *)a->colptr;
    A.i = (void *)a->rowind;
    A.x = (void *)values;
    A.stype = 1;
    A.itype = CHOLMOD_LONG;
    A.xtype = CHOLMOD_REAL;
    A.dtype = CHOLMOD_DOUBLE;
    A.sorted = 1;
    A.packed = 1;
    return A;
}

/* Map a CHOLMOD failure status to ours. */
static cs_status backend_error(const cholmod_common *cm, const char *what, cs_error *err)
{
    if (cm->status == CHOLMOD_OUT_OF_MEMORY)
        return cs_error_set(err, CS_ERR_NOMEM, "cholesky: %s: out of memory", what);
    return cs_error_set(err, CS_ERR_BACKEND, "cholesky: %s failed (CHOLMOD status %d)", what,
                        cm->status);
}

static cs_status check_matrix(const cs_cholesky *c, const cs_sparse *a, cs_error *err)
{
    if (!c || !a) return cs_error_set(err, CS_ERR_INVALID, "cholesky: NULL object or matrix");
    if (a->n <= 0) return cs_error_set(err, CS_ERR_INVALID, "cholesky: empty matrix");
    return CS_OK;
}

/* P A Pᵀ of a's pattern (upper triangle) for the permutation perm, and the position of every
 * entry of a in it (c->pa, c->slot). */
static cs_status build_permuted(cs_cholesky *c, const cs_sparse *a, cs_error *err)
{
    int64_t n = a->n, nnz = a->nnz;
    int64_t *inv = cs_malloc((size_t)n * sizeof *inv), *rows = cs_malloc((size_t)nnz * sizeof *rows);
    int64_t *cols = cs_malloc((size_t)nnz * sizeof *cols);
    c->slot = cs_malloc((size_t)nnz * sizeof *c->slot);
    c->pb = cs_malloc((size_t)n * sizeof *c->pb);
    cs_status st = CS_OK;
    if (!inv || !rows || !cols || !c->slot || !c->pb) {
        st = cs_error_set(err, CS_ERR_NOMEM, "cholesky: cannot allocate the permuted pattern");
        goto done;
    }
    for (int64_t k = 0; k < n; ++k) inv[c->perm[k]] = k;
    for (int64_t j = 0; j < n; ++j)
        for (int64_t p = a->colptr[j]; p < a->colptr[j + 1]; ++p) rows[p] = inv[a->rowind[p]], cols[p] = inv[j];
    c->pa = cs_sparse_create(n, nnz, rows, cols, err);
    if (!c->pa) {
        st = err ? err->status : CS_ERR_NOMEM;
        goto done;
    }
    for (int64_t p = 0; p < nnz; ++p) {
        int64_t i = rows[p] < cols[p] ? rows[p] : cols[p], j = rows[p] < cols[p] ? cols[p] : rows[p];
        c->slot[p] = cs_sparse_find(c->pa, i, j);
    }
done:
    cs_free(inv), cs_free(rows), cs_free(cols);
    return st;
}

cs_status cs_cholesky_analyze(cs_cholesky *c, const cs_sparse *a, cs_error *err)
{
    cs_status st = check_matrix(c, a, err);
    if (st != CS_OK) return st;
    cholmod_l_free_factor(&c->L, &c->cm);
    cs_free(c->perm), cs_free(c->slot), cs_free(c->pb);
    c->perm = c->slot = NULL, c->pb = NULL;
    cs_sparse_destroy(&c->pa);
    c->factored = false;
    double *ws = cs_realloc(c->shifted, (size_t)a->nnz * sizeof *ws);
    if (!ws) return cs_error_set(err, CS_ERR_NOMEM, "cholesky: cannot allocate shift workspace");
    c->shifted = ws;
    /* 1. ordering (and the simplicial/supernodal choice) on a itself */
    cholmod_sparse A = wrap(a, a->values);
    cholmod_factor *L0 = cholmod_l_analyze(&A, &c->cm);
    if (!L0) return backend_error(&c->cm, "symbolic analysis", err);
    int super = L0->is_super;
    c->perm = cs_malloc((size_t)a->n * sizeof *c->perm);
    if (c->perm) memcpy(c->perm, L0->Perm, (size_t)a->n * sizeof *c->perm);
    cholmod_l_free_factor(&L0, &c->cm);
    if (!c->perm) return cs_error_set(err, CS_ERR_NOMEM, "cholesky: cannot allocate the permutation");
    if ((st = build_permuted(c, a, err)) != CS_OK) return st;
    /* 2. the permuted matrix in natural order (its elimination tree is already postordered) */
    cholmod_common saved = c->cm;
    c->cm.nmethods = 1;
    c->cm.method[0].ordering = CHOLMOD_NATURAL;
    c->cm.postorder = 0;
    c->cm.supernodal = super ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    cholmod_sparse PA = wrap(c->pa, c->pa->values);
    c->L = cholmod_l_analyze(&PA, &c->cm);
    c->cm.nmethods = saved.nmethods;
    c->cm.method[0] = saved.method[0];
    c->cm.postorder = saved.postorder;
    c->cm.supernodal = saved.supernodal;
    if (!c->L) return backend_error(&c->cm, "symbolic analysis", err);
    c->n = a->n;
    c->nnz = a->nnz;
    return CS_OK;
}

/* Analyze on first use; a later matrix must have the analyzed dimensions. */
static cs_status ensure_analyzed(cs_cholesky *c, const cs_sparse *a, cs_error *err)
{
    if (!c->L) return cs_cholesky_analyze(c, a, err);
    if (a->n != c->n || a->nnz != c->nnz)
        return cs_error_set(err, CS_ERR_INVALID,
                            "cholesky: matrix (n = %lld, nnz = %lld) differs from the analyzed "
                            "pattern (n = %lld, nnz = %lld)",
                            (long long)a->n, (long long)a->nnz, (long long)c->n, (long long)c->nnz);
    return CS_OK;
}

/* Numeric factorization of (pattern of a, values) + beta*I, timed and counted. */
static cs_status factor_values(cs_cholesky *c, const cs_sparse *a, const double *values,
                               double beta, cs_error *err)
{
    if (!cs_all_finite(values, (size_t)a->nnz))
        return cs_error_set(err, CS_ERR_INVALID, "cholesky: matrix has NaN or Inf entries");
    double t0 = cs_clock_seconds();
    for (int64_t p = 0; p < c->nnz; ++p) c->pa->values[c->slot[p]] = values[p];
    cholmod_sparse A = wrap(c->pa, c->pa->values);
    double b[2] = {beta, 0.0};
    int ok = cholmod_l_factorize_p(&A, b, NULL, 0, c->L, &c->cm);
    c->seconds += cs_clock_seconds() - t0;
    ++c->count;
    c->factored = false;
    if (c->cm.status == CHOLMOD_NOT_POSDEF || (ok && c->L->minor < (size_t)c->n))
        return CS_NOT_POSDEF;
    if (!ok || c->cm.status < 0) return backend_error(&c->cm, "numeric factorization", err);
    c->factored = true;
    return CS_OK;
}

cs_status cs_cholesky_factor(cs_cholesky *c, const cs_sparse *a, double shift, cs_error *err)
{
    cs_status st = check_matrix(c, a, err);
    if (st != CS_OK) return st;
    if (!isfinite(shift)) return cs_error_set(err, CS_ERR_INVALID, "cholesky: shift is not finite");
    st = ensure_analyzed(c, a, err);
    return st != CS_OK ? st : factor_values(c, a, a->values, shift, err);
}

cs_status cs_cholesky_factor_diag(cs_cholesky *c, const cs_sparse *a, double shift,
                                  const double *d, cs_error *err)
{
    cs_status st = check_matrix(c, a, err);
    if (st != CS_OK) return st;
    if (!d) return cs_error_set(err, CS_ERR_INVALID, "cholesky: diagonal d is NULL");
    if (!isfinite(shift) || !cs_all_finite(d, (size_t)a->n))
        return cs_error_set(err, CS_ERR_INVALID, "cholesky: shift or diagonal d is not finite");
    if ((st = ensure_analyzed(c, a, err)) != CS_OK) return st;
    memcpy(c->shifted, a->values, (size_t)a->nnz * sizeof *c->shifted);
    for (int64_t j = 0; j < a->n; ++j) {
        int64_t p = cs_sparse_find(a, j, j);
        if (p >= 0)
            c->shifted[p] += shift * d[j];
        else if (shift * d[j] != 0.0)
            return cs_error_set(err, CS_ERR_INVALID, "cholesky: diagonal (%lld, %lld) not in the pattern",
                                (long long)j, (long long)j);
    }
    return factor_values(c, a, c->shifted, 0.0, err);
}

cs_status cs_cholesky_solve(cs_cholesky *c, const double *b, double *x, cs_error *err)
{
    if (!c || !b || !x) return cs_error_set(err, CS_ERR_INVALID, "cholesky: NULL object or vector");
    if (!c->L || c->count == 0)
        return cs_error_set(err, CS_ERR_INVALID, "cholesky: solve before any factorization");
    if (!c->factored)
        return cs_error_set(err, CS_NOT_POSDEF, "cholesky: last factorization failed (not positive definite)");
    cholmod_dense B;
    memset(&B, 0, sizeof B);
    B.nrow = B.d = B.nzmax = (size_t)c->n;
    B.ncol = 1;
    for (int64_t k = 0; k < c->n; ++k) c->pb[k] = b[c->perm[k]];
    B.x = c->pb;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    /* The solution lands in the reusable X, so b and x may alias. */
    if (!cholmod_l_solve2(CHOLMOD_A, c->L, &B, NULL, &c->X, NULL, &c->Y, &c->E, &c->cm))
        return backend_error(&c->cm, "solve", err);
    const double *px = c->X->x;
    for (int64_t k = 0; k < c->n; ++k) x[c->perm[k]] = px[k];
    return CS_OK;
}

double cs_cholesky_factor_seconds(const cs_cholesky *c) { return c ? c->seconds : 0.0; }

int64_t cs_cholesky_factor_count(const cs_cholesky *c) { return c ? c->count : 0; }

int64_t cs_cholesky_factor_nnz(const cs_cholesky *c)
{
    /* Common->lnz is nnz(L) from the symbolic analysis (the supernodal storage is larger). */
    return (c && c->count > 0) ? (int64_t)c->cm.lnz : 0;
}
