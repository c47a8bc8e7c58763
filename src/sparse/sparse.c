/* Symmetric sparse matrices with a fixed pattern (see include/cshell/sparse.h).
 *
 * Storage: upper triangle (row <= column) in compressed columns, rows sorted and
 * unique within each column, so an entry is found by binary search and the arrays
 * can be handed to CHOLMOD (stype = 1) without conversion. The diagonal is always
 * part of the pattern: a Hessian shift (A + tau*M) then never needs new entries. */
#include "cshell/sparse.h"

#include <assert.h>
#include <stdlib.h>
#include <string.h>

/* Allocate a matrix with room for nnz entries (colptr, rowind, values uninitialized). */
static cs_sparse *sparse_alloc(int64_t n, int64_t nnz, cs_error *err)
{
    cs_sparse *a = cs_calloc(1, sizeof *a);
    if (a) {
        a->n = n;
        a->nnz = nnz;
        a->colptr = cs_malloc((size_t)(n + 1) * sizeof *a->colptr);
        /* at least one element, so that cs_malloc(0) returning NULL is not taken for failure */
        a->rowind = cs_malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof *a->rowind);
        a->values = cs_malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof *a->values);
    }
    if (!a || !a->colptr || !a->rowind || !a->values) {
        cs_sparse_destroy(&a);
        cs_error_set(err, CS_ERR_NOMEM, "sparse: cannot allocate a %lld x %lld matrix with %lld entries",
                     (long long)n, (long long)n, (long long)nnz);
        return NULL;
    }
    return a;
}

void cs_sparse_destroy(cs_sparse **a)
{
    if (!a || !*a) return;
    cs_free((*a)->colptr);
    cs_free((*a)->rowind);
    cs_free((*a)->values);
    cs_free(*a);
    *a = NULL;
}

static cs_status check_pairs(int64_t n, int64_t m, const int64_t *rows, const int64_t *cols,
                             cs_error *err)
{
    if (n <= 0) return cs_error_set(err, CS_ERR_INVALID, "sparse: dimension n = %lld must be > 0", (long long)n);
    if (m < 0) return cs_error_set(err, CS_ERR_INVALID, "sparse: pair count m = %lld must be >= 0", (long long)m);
    if (m > 0 && (!rows || !cols)) return cs_error_set(err, CS_ERR_INVALID, "sparse: rows/cols are NULL");
    for (int64_t k = 0; k < m; ++k)
        if (rows[k] < 0 || rows[k] >= n || cols[k] < 0 || cols[k] >= n)
            return cs_error_set(err, CS_ERR_INVALID, "sparse: pair %lld = (%lld, %lld) outside 0..%lld",
                                (long long)k, (long long)rows[k], (long long)cols[k],
                                (long long)(n - 1));
    return CS_OK;
}

static int cmp_int64(const void *pa, const void *pb)
{
    int64_t a = *(const int64_t *)pa, b = *(const int64_t *)pb;
    return (a > b) - (a < b);
}

/* Scatter the m pairs (mapped to the upper triangle) plus the diagonal into columns:
 * start[j] gets the start of column j, rows[] the unsorted rows with duplicates. */
static void bucket_by_column(int64_t n, int64_t m, const int64_t *ri, const int64_t *ci,
                             int64_t *start, int64_t *next, int64_t *rows)
{
    for (int64_t j = 0; j <= n; ++j) start[j] = 0;
    for (int64_t k = 0; k < m; ++k) ++start[(ri[k] > ci[k] ? ri[k] : ci[k]) + 1];
    for (int64_t j = 0; j < n; ++j) start[j + 1] += start[j] + 1; /* +1: the diagonal */
    for (int64_t j = 0; j < n; ++j) {
        next[j] = start[j] + 1;
        rows[start[j]] = j;
    }
    for (int64_t k = 0; k < m; ++k) {
        int64_t i = ri[k] < ci[k] ? ri[k] : ci[k], j = ri[k] > ci[k] ? ri[k] : ci[k];
        rows[next[j]++] = i;
    }
}

/* Drop each column's duplicates (mark: n entries, reused as the column seen last per row), sort the
 * distinct rows (insertion sort for the usual short columns, qsort beyond) and compact into a. The
 * duplicates are most of the pairs (every element adds its whole stencil), so they go first: a
 * linkage's pattern was mostly qsort of them before. */
static void compress_columns(const int64_t *start, int64_t *rows, int64_t *mark, cs_sparse *a)
{
    int64_t nz = 0;
    for (int64_t j = 0; j < a->n; ++j) mark[j] = -1;
    for (int64_t j = 0; j < a->n; ++j) {
        int64_t *col = rows + start[j], len = start[j + 1] - start[j], u = 0;
        for (int64_t p = 0; p < len; ++p)
            if (mark[col[p]] != j) mark[col[p]] = j, col[u++] = col[p];
        if (u > 64) {
            qsort(col, (size_t)u, sizeof *col, cmp_int64);
        } else {
            for (int64_t p = 1; p < u; ++p) {
                int64_t r = col[p], q = p;
                for (; q > 0 && col[q - 1] > r; --q) col[q] = col[q - 1];
                col[q] = r;
            }
        }
        a->colptr[j] = nz;
        memcpy(a->rowind + nz, col, (size_t)u * sizeof *col);
        nz += u;
    }
    a->colptr[a->n] = nz;
    a->nnz = nz;
}

/* Give back the room of dropped duplicates (a failed shrink keeps the larger arrays). */
static void shrink(cs_sparse *a)
{
    int64_t *r = cs_realloc(a->rowind, (size_t)a->nnz * sizeof *r);
    if (r) a->rowind = r;
    double *v = cs_realloc(a->values, (size_t)a->nnz * sizeof *v);
    if (v) a->values = v;
}

cs_sparse *cs_sparse_create(int64_t n, int64_t m, const int64_t *rows, const int64_t *cols,
                            cs_error *err)
{
    if (check_pairs(n, m, rows, cols, err) != CS_OK) return NULL;
    int64_t total = m + n;
    int64_t *start = cs_malloc((size_t)(n + 1) * sizeof *start);
    int64_t *next = cs_malloc((size_t)n * sizeof *next);
    int64_t *tmp = cs_malloc((size_t)total * sizeof *tmp);
    cs_sparse *a = NULL;
    if (!start || !next || !tmp)
        cs_error_set(err, CS_ERR_NOMEM, "sparse: cannot allocate pattern workspace (%lld pairs)",
                     (long long)m);
    else if ((a = sparse_alloc(n, total, err)) != NULL) {
        bucket_by_column(n, m, rows, cols, start, next, tmp);
        compress_columns(start, tmp, next, a);
        shrink(a);
        cs_sparse_zero(a);
    }
    cs_free(start);
    cs_free(next);
    cs_free(tmp);
    return a;
}

cs_sparse *cs_sparse_clone(const cs_sparse *a, cs_error *err)
{
    if (!a) {
        cs_error_set(err, CS_ERR_INVALID, "sparse: clone of a NULL matrix");
        return NULL;
    }
    cs_sparse *b = sparse_alloc(a->n, a->nnz, err);
    if (!b) return NULL;
    memcpy(b->colptr, a->colptr, (size_t)(a->n + 1) * sizeof *a->colptr);
    memcpy(b->rowind, a->rowind, (size_t)a->nnz * sizeof *a->rowind);
    memcpy(b->values, a->values, (size_t)a->nnz * sizeof *a->values);
    return b;
}

int64_t cs_sparse_find(const cs_sparse *a, int64_t i, int64_t j)
{
    if (i > j) {
        int64_t t = i;
        i = j;
        j = t;
    }
    if (i < 0 || j >= a->n) return -1;
    int64_t lo = a->colptr[j], hi = a->colptr[j + 1]; /* search rows in [lo, hi) */
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (a->rowind[mid] < i)
            lo = mid + 1;
        else
            hi = mid;
    }
    return (lo < a->colptr[j + 1] && a->rowind[lo] == i) ? lo : -1;
}

void cs_sparse_zero(cs_sparse *a) { memset(a->values, 0, (size_t)a->nnz * sizeof *a->values); }

void cs_sparse_add(cs_sparse *a, int64_t i, int64_t j, double v)
{
    int64_t p = cs_sparse_find(a, i, j);
    assert(p >= 0 && "cs_sparse_add: entry outside the pattern");
    if (p >= 0) a->values[p] += v;
}

void cs_sparse_add_block(cs_sparse *a, int k, const int64_t *idx, const double *block)
{
    /* A[gi][gj] += block[r][c] for all r, c; the block is symmetric, so the stored upper
     * triangle receives the (r, c) with gi <= gj (both orders when gi == gj). */
    for (int r = 0; r < k; ++r) {
        if (idx[r] < 0) continue;
        for (int c = 0; c < k; ++c)
            if (idx[c] >= idx[r]) cs_sparse_add(a, idx[r], idx[c], block[r * k + c]);
    }
}

void cs_sparse_matvec(const cs_sparse *a, const double *x, double *y)
{
    memset(y, 0, (size_t)a->n * sizeof *y);
    for (int64_t j = 0; j < a->n; ++j)
        for (int64_t p = a->colptr[j]; p < a->colptr[j + 1]; ++p) {
            int64_t i = a->rowind[p];
            y[i] += a->values[p] * x[j];
            if (i != j) y[j] += a->values[p] * x[i];
        }
}

double cs_sparse_get(const cs_sparse *a, int64_t i, int64_t j)
{
    int64_t p = cs_sparse_find(a, i, j);
    return p >= 0 ? a->values[p] : 0.0;
}

/* newidx[i] = position of i among the kept variables, -1 when dropped; returns their count. */
static int64_t renumber(int64_t n, const bool *keep, int64_t *newidx)
{
    int64_t k = 0;
    for (int64_t i = 0; i < n; ++i) newidx[i] = keep[i] ? k++ : -1;
    return k;
}

/* Count (fill == false) or fill the kept entries; returns their number. The renumbering is
 * monotone, so sorted rows stay sorted and the upper triangle stays upper. */
static int64_t sub_entries(const cs_sparse *a, const int64_t *newidx, cs_sparse *sub, int64_t *map)
{
    int64_t nz = 0;
    for (int64_t j = 0; j < a->n; ++j) {
        if (newidx[j] < 0) continue;
        if (sub) sub->colptr[newidx[j]] = nz;
        for (int64_t p = a->colptr[j]; p < a->colptr[j + 1]; ++p) {
            if (newidx[a->rowind[p]] < 0) continue;
            if (sub) {
                sub->rowind[nz] = newidx[a->rowind[p]];
                sub->values[nz] = a->values[p];
                map[nz] = p;
            }
            ++nz;
        }
    }
    if (sub) sub->colptr[sub->n] = nz;
    return nz;
}

cs_sparse *cs_sparse_submatrix(const cs_sparse *a, const bool *keep, int64_t **map,
                               cs_error *err)
{
    if (!a || a->n <= 0 || !keep || !map) {
        cs_error_set(err, CS_ERR_INVALID, "sparse: submatrix needs a non-empty matrix, keep[] and map");
        return NULL;
    }
    *map = NULL;
    int64_t *newidx = cs_calloc((size_t)a->n, sizeof *newidx);
    if (!newidx) {
        cs_error_set(err, CS_ERR_NOMEM, "sparse: cannot allocate submatrix workspace");
        return NULL;
    }
    int64_t k = renumber(a->n, keep, newidx);
    int64_t nz = sub_entries(a, newidx, NULL, NULL);
    cs_sparse *sub = NULL;
    if (k == 0) {
        cs_error_set(err, CS_ERR_INVALID, "sparse: submatrix keeps no variable");
    } else if ((sub = sparse_alloc(k, nz, err)) != NULL) {
        *map = cs_malloc((size_t)(nz > 0 ? nz : 1) * sizeof **map);
        if (*map)
            sub_entries(a, newidx, sub, *map);
        else {
            cs_sparse_destroy(&sub);
            cs_error_set(err, CS_ERR_NOMEM, "sparse: cannot allocate submatrix map");
        }
    }
    cs_free(newidx);
    return sub;
}

void cs_sparse_submatrix_update(const cs_sparse *a, const int64_t *map, cs_sparse *sub)
{
    for (int64_t k = 0; k < sub->nnz; ++k) sub->values[k] = a->values[map[k]];
}
