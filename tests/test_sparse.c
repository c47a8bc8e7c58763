/* Tests of the symmetric sparse matrix and its CHOLMOD Cholesky factorization. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/sparse.h"

/* LAPACK dense Cholesky solve (reference solutions). */
void dposv_(const char *uplo, const int *n, const int *nrhs, double *a, const int *lda, double *b,
            const int *ldb, int *info);

/* Solve the dense SPD system a x = b (a overwritten, x = b on entry). */
static void dense_spd_solve(int n, double *a, double *x)
{
    int one = 1, info = 0;
    dposv_("U", &n, &one, a, &n, x, &n, &info);
    assert_int_equal(info, 0);
}

/* A matrix paired with a dense n x n copy, filled together by put(). */
typedef struct pair_matrix {
    cs_sparse *a;
    double *dense;
} pair_matrix;

static void put(pair_matrix *m, int64_t i, int64_t j, double v)
{
    int64_t n = m->a->n;
    cs_sparse_add(m->a, i, j, v);
    m->dense[i * n + j] += v;
    if (i != j) m->dense[j * n + i] += v;
}

/* Pattern and values of the 5-point Laplacian on a g x g grid, plus diag_extra on the diagonal. */
static pair_matrix grid_laplacian(int64_t g, double diag_extra)
{
    int64_t n = g * g, m = 0;
    int64_t *ri = cs_calloc((size_t)(2 * n), sizeof *ri), *ci = cs_calloc((size_t)(2 * n), sizeof *ci);
    for (int64_t y = 0; y < g; ++y)
        for (int64_t x = 0; x < g; ++x) {
            int64_t k = y * g + x;
            if (x + 1 < g) ri[m] = k, ci[m++] = k + 1;
            if (y + 1 < g) ri[m] = k + g, ci[m++] = k; /* lower triangle on purpose */
        }
    pair_matrix p = {cs_sparse_create(n, m, ri, ci, NULL), cs_calloc((size_t)(n * n), sizeof(double))};
    assert_non_null(p.a);
    for (int64_t k = 0; k < n; ++k) put(&p, k, k, 4.0 + diag_extra);
    for (int64_t e = 0; e < m; ++e) put(&p, ri[e], ci[e], -1.0);
    cs_free(ri);
    cs_free(ci);
    return p;
}

static void pair_free(pair_matrix *p)
{
    cs_sparse_destroy(&p->a);
    cs_free(p->dense);
}

static void sparse_pattern_merges_duplicates_and_triangles(void **state)
{
    (void)state;
    const int64_t rows[] = {0, 1, 2, 3, 1, 0, 0, 3};
    const int64_t cols[] = {1, 0, 3, 2, 1, 3, 1, 0};
    cs_error err;
    cs_sparse *a = cs_sparse_create(4, 8, rows, cols, &err);
    assert_non_null(a);
    /* upper pattern: (0,1), (2,3), (0,3) plus the whole diagonal */
    const int64_t colptr[] = {0, 1, 3, 4, 7}, rowind[] = {0, 0, 1, 2, 0, 2, 3};
    assert_int_equal(a->n, 4);
    assert_int_equal(a->nnz, 7);
    assert_memory_equal(a->colptr, colptr, sizeof colptr);
    assert_memory_equal(a->rowind, rowind, sizeof rowind);
    for (int64_t k = 0; k < a->nnz; ++k) assert_true(a->values[k] == 0.0);
    assert_int_equal(cs_sparse_find(a, 3, 0), 4);
    assert_int_equal(cs_sparse_find(a, 0, 3), 4);
    assert_int_equal(cs_sparse_find(a, 2, 2), 3);
    assert_int_equal(cs_sparse_find(a, 1, 2), -1);
    assert_int_equal(cs_sparse_find(a, 0, 4), -1);
    assert_int_equal(cs_sparse_find(a, -1, 0), -1);
    cs_sparse_destroy(&a);
    assert_null(a);
    cs_sparse_destroy(&a); /* destroying NULL is a no-op */
}

/* Random pairs with many duplicates, columns of every length (the last ones denser than 64 distinct
 * rows, past the insertion sort): the pattern is exactly the set of their upper-triangle entries
 * and the diagonal, each column sorted. */
static void sparse_pattern_random_pairs_against_dense(void **state)
{
    (void)state;
    enum { N = 150, M = 40000 };
    static int64_t r[M], c[M];
    static bool dense[N][N];
    cs_test_rng rng = {7};
    for (int i = 0; i < N; ++i) dense[i][i] = true;
    for (int k = 0; k < M; ++k) {
        int64_t j = (int64_t)cs_test_uniform(&rng, 0, N), i = (int64_t)cs_test_uniform(&rng, 0, (double)(j + 1));
        if (k % 5 == 0) i = j / 2; /* duplicates */
        r[k] = k % 2 ? i : j, c[k] = k % 2 ? j : i;
        dense[i][j] = true;
    }
    cs_error err;
    cs_sparse *a = cs_sparse_create(N, M, r, c, &err);
    assert_non_null(a);
    int64_t nz = 0, longest = 0;
    for (int64_t j = 0; j < N; ++j) {
        assert_int_equal(a->colptr[j], nz);
        for (int64_t i = 0; i <= j; ++i)
            if (dense[i][j]) assert_int_equal(a->rowind[nz++], i);
        longest = a->colptr[j + 1] - a->colptr[j] > longest ? a->colptr[j + 1] - a->colptr[j] : longest;
    }
    printf("    %d pairs: %lld entries, longest column %lld\n", M, (long long)a->nnz, (long long)longest);
    assert_int_equal(a->colptr[N], nz);
    assert_int_equal(a->nnz, nz);
    assert_true(longest > 64);
    cs_sparse_destroy(&a);
}

static void sparse_create_rejects_bad_input(void **state)
{
    (void)state;
    const int64_t rows[] = {0, 2}, cols[] = {1, 3}, neg[] = {0, -1};
    cs_error err;
    assert_null(cs_sparse_create(0, 0, NULL, NULL, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_null(cs_sparse_create(3, 2, rows, cols, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "outside"));
    assert_null(cs_sparse_create(4, 2, rows, neg, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_null(cs_sparse_create(4, -1, rows, cols, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_null(cs_sparse_create(4, 2, NULL, cols, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    cs_sparse *diag_only = cs_sparse_create(3, 0, NULL, NULL, &err);
    assert_non_null(diag_only);
    assert_int_equal(diag_only->nnz, 3);
    cs_sparse_destroy(&diag_only);
}

static void sparse_add_block_scatters_symmetric_blocks(void **state)
{
    (void)state;
    const int64_t rows[] = {0, 0, 1}, cols[] = {2, 3, 3};
    cs_sparse *a = cs_sparse_create(4, 3, rows, cols, NULL);
    assert_non_null(a);
    /* 3 x 3 block on variables {2, skipped, 0} */
    const int64_t idx[] = {2, -1, 0};
    const double blk[] = {1, 9, 2, 9, 9, 9, 2, 9, 3};
    cs_sparse_add_block(a, 3, idx, blk);
    assert_true(cs_sparse_get(a, 2, 2) == 1.0);
    assert_true(cs_sparse_get(a, 0, 2) == 2.0);
    assert_true(cs_sparse_get(a, 2, 0) == 2.0);
    assert_true(cs_sparse_get(a, 0, 0) == 3.0);
    /* a repeated index collects all four entries of the 2 x 2 block on the diagonal */
    const int64_t rep[] = {3, 3};
    const double b2[] = {1, 10, 10, 100};
    cs_sparse_add_block(a, 2, rep, b2);
    assert_true(cs_sparse_get(a, 3, 3) == 121.0);
    cs_sparse_add(a, 3, 1, 0.5);
    assert_true(cs_sparse_get(a, 1, 3) == 0.5);
    assert_true(cs_sparse_get(a, 1, 2) == 0.0); /* outside the pattern */
    cs_sparse_zero(a);
    assert_true(cs_sparse_get(a, 3, 3) == 0.0);
    cs_sparse_destroy(&a);
}

/* Random SPD matrix on a random pattern: B + B^T plus a dominant diagonal. */
static pair_matrix random_spd(int64_t n, int64_t m, cs_test_rng *rng)
{
    int64_t *ri = cs_calloc((size_t)m, sizeof *ri), *ci = cs_calloc((size_t)m, sizeof *ci);
    for (int64_t k = 0; k < m; ++k) {
        ri[k] = (int64_t)cs_test_uniform(rng, 0, (double)n);
        ci[k] = (int64_t)cs_test_uniform(rng, 0, (double)n);
    }
    pair_matrix p = {cs_sparse_create(n, m, ri, ci, NULL), cs_calloc((size_t)(n * n), sizeof(double))};
    assert_non_null(p.a);
    for (int64_t k = 0; k < m; ++k) put(&p, ri[k], ci[k], cs_test_uniform(rng, -1, 1));
    for (int64_t i = 0; i < n; ++i) put(&p, i, i, 2.0 * (double)m / (double)n + 1.0);
    cs_free(ri);
    cs_free(ci);
    return p;
}

static void sparse_matvec_matches_dense(void **state)
{
    (void)state;
    cs_test_rng rng = {0x9e3779b97f4a7c15ULL};
    const int64_t n = 40;
    pair_matrix p = random_spd(n, 150, &rng);
    double x[40], y[40], ref[40];
    for (int64_t i = 0; i < n; ++i) x[i] = cs_test_uniform(&rng, -1, 1);
    for (int64_t i = 0; i < n; ++i) {
        ref[i] = 0;
        for (int64_t j = 0; j < n; ++j) ref[i] += p.dense[i * n + j] * x[j];
    }
    cs_sparse_matvec(p.a, x, y);
    CS_CHECK_REL("matvec vs dense (n = 40)", cs_test_rel_err(y, ref, (size_t)n, 1e-300), 1e-14);
    cs_sparse *c = cs_sparse_clone(p.a, NULL);
    assert_non_null(c);
    assert_int_equal(c->nnz, p.a->nnz);
    assert_memory_equal(c->values, p.a->values, (size_t)c->nnz * sizeof *c->values);
    assert_memory_equal(c->rowind, p.a->rowind, (size_t)c->nnz * sizeof *c->rowind);
    cs_sparse_destroy(&c);
    pair_free(&p);
}

static void sparse_submatrix_maps_and_updates(void **state)
{
    (void)state;
    cs_test_rng rng = {12345};
    const int64_t n = 12;
    pair_matrix p = random_spd(n, 40, &rng);
    bool keep[12];
    int64_t old[12], k = 0;
    for (int64_t i = 0; i < n; ++i)
        if ((keep[i] = (i % 3 != 1))) old[k++] = i;
    int64_t *map = NULL;
    cs_error err;
    cs_sparse *s = cs_sparse_submatrix(p.a, keep, &map, &err);
    assert_non_null(s);
    assert_int_equal(s->n, k);
    for (int64_t i = 0; i < k; ++i)
        for (int64_t j = 0; j < k; ++j) {
            assert_true(cs_sparse_get(s, i, j) == cs_sparse_get(p.a, old[i], old[j]));
            assert_true((cs_sparse_find(s, i, j) < 0) == (cs_sparse_find(p.a, old[i], old[j]) < 0));
        }
    for (int64_t q = 0; q < p.a->nnz; ++q) p.a->values[q] = 2.0 * p.a->values[q] + 1.0;
    cs_sparse_submatrix_update(p.a, map, s);
    for (int64_t i = 0; i < k; ++i)
        for (int64_t j = i; j < k; ++j)
            assert_true(cs_sparse_get(s, i, j) == cs_sparse_get(p.a, old[i], old[j]));
    bool none[12] = {false};
    int64_t *map2 = NULL;
    assert_null(cs_sparse_submatrix(p.a, none, &map2, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    cs_free(map);
    cs_sparse_destroy(&s);
    pair_free(&p);
}

/* Factor and solve with one backend configuration; returns the relative error. */
static double laplacian_solve_error(const pair_matrix *p, cs_cholesky_def def)
{
    int64_t n = p->a->n;
    double *b = cs_malloc((size_t)n * sizeof *b), *x = cs_malloc((size_t)n * sizeof *x);
    double *ref = cs_malloc((size_t)n * sizeof *ref), *dense = cs_malloc((size_t)(n * n) * sizeof *dense);
    cs_test_rng rng = {777};
    for (int64_t i = 0; i < n; ++i) ref[i] = b[i] = cs_test_uniform(&rng, -1, 1);
    memcpy(dense, p->dense, (size_t)(n * n) * sizeof *dense);
    dense_spd_solve((int)n, dense, ref);
    cs_error err;
    cs_cholesky *c = cs_cholesky_create(&def, &err);
    assert_non_null(c);
    assert_int_equal(cs_cholesky_factor(c, p->a, 0.0, &err), CS_OK);
    assert_int_equal(cs_cholesky_solve(c, b, x, &err), CS_OK);
    assert_true(cs_cholesky_factor_nnz(c) >= n);
    assert_int_equal(cs_cholesky_factor_count(c), 1);
    assert_true(cs_cholesky_factor_seconds(c) >= 0.0);
    double e = cs_test_rel_err(x, ref, (size_t)n, 1e-300);
    cs_cholesky_solve(c, b, b, &err); /* aliased b and x */
    assert_true(cs_test_rel_err(b, x, (size_t)n, 1e-300) == 0.0);
    cs_cholesky_destroy(&c);
    assert_null(c);
    cs_free(b);
    cs_free(x);
    cs_free(ref);
    cs_free(dense);
    return e;
}

static void sparse_cholesky_solves_grid_laplacian(void **state)
{
    (void)state;
    pair_matrix p = grid_laplacian(20, 0.01); /* 400 unknowns, condition ~ 150 */
    cs_cholesky_def def = cs_cholesky_def_default();
    CS_CHECK_REL("Laplacian 20x20, automatic mode", laplacian_solve_error(&p, def), 1e-12);
    def.automatic = false;
    CS_CHECK_REL("Laplacian 20x20, supernodal, default ordering",
                 laplacian_solve_error(&p, def), 1e-12);
    def.ordering = 1;
    CS_CHECK_REL("Laplacian 20x20, supernodal, AMD", laplacian_solve_error(&p, def), 1e-12);
    def.supernodal = false;
    CS_CHECK_REL("Laplacian 20x20, simplicial, AMD", laplacian_solve_error(&p, def), 1e-12);
    def.ordering = 0;
    CS_CHECK_REL("Laplacian 20x20, simplicial, default ordering",
                 laplacian_solve_error(&p, def), 1e-12);
    pair_free(&p);
}

/* |(A + shift*I) x - b| / |b| */
static double shifted_residual(const cs_sparse *a, double shift, const double *x, const double *b)
{
    double r[64];
    cs_sparse_matvec(a, x, r);
    for (int64_t i = 0; i < a->n; ++i) r[i] += shift * x[i];
    return cs_test_rel_err(r, b, (size_t)a->n, 1e-300);
}

static void indefinite_detected_and_shift_cures(bool supernodal)
{
    /* Laplacian minus 3 I on a 8x8 grid: eigenvalues in (-2.9, 4.9) */
    pair_matrix p = grid_laplacian(8, -3.0);
    cs_cholesky_def def = cs_cholesky_def_default();
    def.automatic = false;
    def.supernodal = supernodal;
    cs_error err;
    cs_cholesky *c = cs_cholesky_create(&def, &err);
    double b[64], x[64], d[64];
    for (int i = 0; i < 64; ++i) b[i] = 1.0 + 0.01 * i, d[i] = 2.0;
    cs_error_clear(&err);
    assert_int_equal(cs_cholesky_factor(c, p.a, 0.0, &err), CS_NOT_POSDEF);
    assert_int_equal(err.status, CS_OK); /* a warning: no message needed */
    assert_int_equal(cs_cholesky_solve(c, b, x, &err), CS_NOT_POSDEF);
    assert_int_equal(cs_cholesky_factor(c, p.a, 3.5, &err), CS_OK);
    assert_int_equal(cs_cholesky_solve(c, b, x, &err), CS_OK);
    CS_CHECK_REL("(A + 3.5 I) x = b residual", shifted_residual(p.a, 3.5, x, b), 1e-13);
    assert_int_equal(cs_cholesky_factor_diag(c, p.a, 1.75, d, &err), CS_OK);
    assert_int_equal(cs_cholesky_solve(c, b, x, &err), CS_OK);
    CS_CHECK_REL("(A + 1.75 diag(2)) x = b residual", shifted_residual(p.a, 3.5, x, b), 1e-13);
    assert_int_equal(cs_cholesky_factor_diag(c, p.a, 0.5, d, &err), CS_NOT_POSDEF);
    assert_int_equal(cs_cholesky_factor_count(c), 4);
    cs_cholesky_destroy(&c);
    pair_free(&p);
}

static void sparse_cholesky_indefinite_supernodal(void **state)
{
    (void)state;
    indefinite_detected_and_shift_cures(true);
}

static void sparse_cholesky_indefinite_simplicial(void **state)
{
    (void)state;
    indefinite_detected_and_shift_cures(false);
}

static void sparse_cholesky_reuses_analysis(void **state)
{
    (void)state;
    pair_matrix p = grid_laplacian(8, 0.5);
    cs_error err;
    cs_cholesky *c = cs_cholesky_create(NULL, &err);
    assert_int_equal(cs_cholesky_analyze(c, p.a, &err), CS_OK);
    double b[64], x[64];
    for (int i = 0; i < 64; ++i) b[i] = sin(0.3 * i);
    assert_int_equal(cs_cholesky_factor(c, p.a, 0.0, &err), CS_OK);
    assert_int_equal(cs_cholesky_solve(c, b, x, &err), CS_OK);
    CS_CHECK_REL("first values", shifted_residual(p.a, 0.0, x, b), 1e-13);
    for (int64_t q = 0; q < p.a->nnz; ++q) p.a->values[q] *= 3.0; /* same pattern, new values */
    assert_int_equal(cs_cholesky_factor(c, p.a, 0.0, &err), CS_OK);
    assert_int_equal(cs_cholesky_solve(c, b, x, &err), CS_OK);
    CS_CHECK_REL("second values, same analysis", shifted_residual(p.a, 0.0, x, b), 1e-13);
    assert_int_equal(cs_cholesky_factor_count(c), 2);
    pair_matrix other = grid_laplacian(5, 0.5); /* a different pattern is refused */
    assert_int_equal(cs_cholesky_factor(c, other.a, 0.0, &err), CS_ERR_INVALID);
    assert_int_equal(cs_cholesky_factor(c, p.a, NAN, &err), CS_ERR_INVALID);
    pair_free(&other);
    cs_cholesky_destroy(&c);
    pair_free(&p);
    cs_cholesky_def bad = cs_cholesky_def_default();
    bad.ordering = 7;
    assert_null(cs_cholesky_create(&bad, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
}

int test_sparse_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(sparse_pattern_merges_duplicates_and_triangles),
        cmocka_unit_test(sparse_pattern_random_pairs_against_dense),
        cmocka_unit_test(sparse_create_rejects_bad_input),
        cmocka_unit_test(sparse_add_block_scatters_symmetric_blocks),
        cmocka_unit_test(sparse_matvec_matches_dense),
        cmocka_unit_test(sparse_submatrix_maps_and_updates),
        cmocka_unit_test(sparse_cholesky_solves_grid_laplacian),
        cmocka_unit_test(sparse_cholesky_indefinite_supernodal),
        cmocka_unit_test(sparse_cholesky_indefinite_simplicial),
        cmocka_unit_test(sparse_cholesky_reuses_analysis),
    };
    return cmocka_run_group_tests_name("sparse", tests, NULL, NULL);
}
