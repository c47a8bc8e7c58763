/* cshell — symmetric sparse matrices with a fixed pattern, and their Cholesky
 * factorization (CHOLMOD behind one backend).
 *
 * Design note: assembly happens many times on the same topology, so a matrix
 * is created once from its pattern (the (i, j) pairs that may be non-zero) and
 * then only its values change. Only the upper triangle (i <= j) is stored, in
 * compressed columns with sorted row indices, 64-bit indices as in cholmod_l.
 * The factorization object keeps the symbolic analysis (fill-reducing ordering)
 * and reuses it for every numeric factorization on the same pattern. */
#ifndef CSHELL_SPARSE_H
#define CSHELL_SPARSE_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Symmetric n x n matrix, upper triangle in CSC form. Fields are read-only for callers. */
typedef struct cs_sparse {
    int64_t n;       /* dimension */
    int64_t nnz;     /* stored entries (upper triangle) */
    int64_t *colptr; /* n + 1 column starts */
    int64_t *rowind; /* nnz row indices, sorted within each column, rowind <= column */
    double *values;  /* nnz values */
} cs_sparse;

/* Build the pattern from m index pairs (either triangle, duplicates allowed) plus the whole
 * diagonal (so that shifts never need new entries); values are zero. */
cs_sparse *cs_sparse_create(int64_t n, int64_t m, const int64_t *rows, const int64_t *cols,
                            cs_error *err);
/* Free a matrix and null the pointer. */
void cs_sparse_destroy(cs_sparse **a);
/* Deep copy (pattern and values). */
cs_sparse *cs_sparse_clone(const cs_sparse *a, cs_error *err);
/* Position of entry (i, j) (either order) in values[], or -1 when outside the pattern. */
int64_t cs_sparse_find(const cs_sparse *a, int64_t i, int64_t j);
/* Set all values to zero, keeping the pattern. */
void cs_sparse_zero(cs_sparse *a);
/* values[(i,j)] += v; entries outside the pattern are a caller bug (asserted). */
void cs_sparse_add(cs_sparse *a, int64_t i, int64_t j, double v);
/* Add a dense k x k symmetric block (row-major) at global indices idx[0..k) (idx < 0 skipped). */
void cs_sparse_add_block(cs_sparse *a, int k, const int64_t *idx, const double *block);
/* y = A x using the full symmetric matrix (x and y must not overlap). */
void cs_sparse_matvec(const cs_sparse *a, const double *x, double *y);
/* Value of entry (i, j), 0 outside the pattern. */
double cs_sparse_get(const cs_sparse *a, int64_t i, int64_t j);

/* Principal submatrix on the variables with keep[i] true, renumbered in order, plus
 * map[k] = index into a->values of each stored entry k of the result (values copied). */
cs_sparse *cs_sparse_submatrix(const cs_sparse *a, const bool *keep, int64_t **map,
                               cs_error *err);
/* Refresh sub->values from a->values through map (from cs_sparse_submatrix). */
void cs_sparse_submatrix_update(const cs_sparse *a, const int64_t *map, cs_sparse *sub);

/* Options of the Cholesky backend. */
typedef struct cs_cholesky_def {
    bool automatic;  /* let CHOLMOD pick supernodal or simplicial from the flop count of the
                        analysis (CHOLMOD_AUTO, switching at 200 flops per entry of L); default
                        true. Rods and rod networks (up to 10^5 variables measured) factor
                        faster simplicial; denser 2D/3D meshes supernodal */
    bool supernodal; /* when not automatic: supernodal (BLAS-3) factorization; default true */
    int ordering;    /* 0 = CHOLMOD default (AMD, then METIS if better), 1 = AMD only; default 0 */
} cs_cholesky_def;

/* Default backend options. */
cs_cholesky_def cs_cholesky_def_default(void);

/* Sparse Cholesky factorization L L^T of a cs_sparse (CHOLMOD). */
typedef struct cs_cholesky cs_cholesky;

/* Create a factorization object (no analysis yet). */
cs_cholesky *cs_cholesky_create(const cs_cholesky_def *def, cs_error *err);
/* Free the object and null the pointer. */
void cs_cholesky_destroy(cs_cholesky **c);
/* Symbolic analysis of a's pattern; done once, reused by every cs_cholesky_factor. */
cs_status cs_cholesky_analyze(cs_cholesky *c, const cs_sparse *a, cs_error *err);
/* Numeric factorization of a + shift*I (analyzing first if needed). Returns CS_NOT_POSDEF
 * (a warning, no message needed) when the matrix is not positive definite. */
cs_status cs_cholesky_factor(cs_cholesky *c, const cs_sparse *a, double shift, cs_error *err);
/* Like cs_cholesky_factor for a + shift*diag(d). */
cs_status cs_cholesky_factor_diag(cs_cholesky *c, const cs_sparse *a, double shift,
                                  const double *d, cs_error *err);
/* Solve (factored matrix) x = b; b and x may alias. CS_NOT_POSDEF when the last factorization failed. */
cs_status cs_cholesky_solve(cs_cholesky *c, const double *b, double *x, cs_error *err);
/* Seconds spent in numeric factorizations since creation (for benchmarks). */
double cs_cholesky_factor_seconds(const cs_cholesky *c);
/* Number of numeric factorizations since creation. */
int64_t cs_cholesky_factor_count(const cs_cholesky *c);
/* Non-zeros of the last factor L (0 before the first factorization). */
int64_t cs_cholesky_factor_nnz(const cs_cholesky *c);

#ifdef __cplusplus
}
#endif
#endif
