/* The eigen-solver (shift-invert Lanczos through CHOLMOD): dense symmetric matrices against
 * LAPACK (dsyev, and dsygv for the generalized problem with a diagonal M), indefinite ones
 * included; a sparse second-difference matrix against its closed-form spectrum; a straight
 * cantilever's lowest bending vibrations against Euler–Bernoulli theory; invalid input. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/eigen.h"
#include "cshell/newton.h"
#include "cshell/rod.h"
#include "straight_rod.h"

extern void dsyev_(const char *jobz, const char *uplo, const int *n, double *a, const int *lda, double *w,
                   double *work, const int *lwork, int *info);
extern void dsygv_(const int *itype, const char *jobz, const char *uplo, const int *n, double *a, const int *lda,
                   double *b, const int *ldb, double *w, double *work, const int *lwork, int *info);

/* A dense symmetric n x n matrix (column-major, both triangles) as a cs_sparse. */
static cs_sparse *dense_sparse(int n, const double *a)
{
    int64_t m = (int64_t)n * (n + 1) / 2, k = 0;
    int64_t *r = cs_malloc(sizeof(int64_t) * (size_t)m), *c = cs_malloc(sizeof(int64_t) * (size_t)m);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i <= j; ++i) r[k] = i, c[k] = j, ++k;
    cs_sparse *s = cs_sparse_create(n, m, r, c, NULL);
    assert_non_null(s);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i <= j; ++i) cs_sparse_add(s, i, j, a[(size_t)j * (size_t)n + (size_t)i]);
    cs_free(r), cs_free(c);
    return s;
}

/* Random symmetric matrix with entries in [-1, 1] plus shift on the diagonal. */
static void random_symmetric(int n, double shift, cs_test_rng *rng, double *a)
{
    for (int j = 0; j < n; ++j)
        for (int i = 0; i <= j; ++i) {
            double v = cs_test_uniform(rng, -1, 1) + (i == j ? shift : 0.0);
            a[(size_t)j * (size_t)n + (size_t)i] = a[(size_t)i * (size_t)n + (size_t)j] = v;
        }
}

/* max over the nev pairs of |λ − λ_ref| / max|λ_ref| (spectrum scale), of 1 − |vᵀ M v_ref| and of
 * the residual |A v − λ M v| / (|A| |v|), |A| the spectral radius. */
static void compare(const cs_sparse *s, const double *mass, int nev, const double *val, const double *vec,
                    const double *ref_val, const double *ref_vec, double scale, double out[3])
{
    int64_t n = s->n;
    double *av = cs_malloc(sizeof(double) * (size_t)n);
    out[0] = out[1] = out[2] = 0;
    for (int k = 0; k < nev; ++k) {
        const double *v = vec + (size_t)k * (size_t)n, *vr = ref_vec + (size_t)k * (size_t)n;
        out[0] = fmax(out[0], fabs(val[k] - ref_val[k]) / scale);
        double dot = 0, res = 0, vn = 0;
        cs_sparse_matvec(s, v, av);
        for (int64_t i = 0; i < n; ++i) {
            double m = mass ? mass[i] : 1.0, r = av[i] - val[k] * m * v[i];
            dot += v[i] * m * vr[i], res += r * r, vn += v[i] * v[i];
        }
        out[1] = fmax(out[1], 1 - fabs(dot));
        out[2] = fmax(out[2], sqrt(res) / (scale * sqrt(vn)));
    }
    cs_free(av);
}

/* Dense cases: a random indefinite matrix and a shifted positive definite one, standard and with
 * a random positive diagonal M, against dsyev / dsygv (itype 1: A x = λ B x, B-normalized x). */
static void eigen_dense_against_lapack(void **state)
{
    (void)state;
    enum { N = 60, NEV = 5 };
    cs_test_rng rng = {4242u};
    double *a = cs_malloc(sizeof(double) * N * N), *b = cs_malloc(sizeof(double) * N * N);
    double *w = cs_malloc(sizeof(double) * N), *mass = cs_malloc(sizeof(double) * N);
    double vals[NEV], *vecs = cs_malloc(sizeof(double) * N * NEV);
    int lwork = 64 * N, info = 0, n = N, one = 1;
    double *work = cs_malloc(sizeof(double) * (size_t)lwork);
    cs_eigen *e = cs_eigen_create(NULL, NULL);
    assert_non_null(e);
    for (int c = 0; c < 4; ++c) {
        bool generalized = c >= 2, definite = c % 2 == 1;
        random_symmetric(N, definite ? 12.0 : 0.0, &rng, a);
        for (int i = 0; i < N; ++i) mass[i] = cs_test_uniform(&rng, 0.5, 2.0);
        cs_sparse *s = dense_sparse(N, a);
        memcpy(b, a, sizeof(double) * N * N);
        if (generalized) {
            double *bm = cs_calloc(N * N, sizeof(double));
            for (int i = 0; i < N; ++i) bm[i * N + i] = mass[i];
            dsygv_(&one, "V", "U", &n, b, &n, bm, &n, w, work, &lwork, &info);
            cs_free(bm);
        } else {
            dsyev_("V", "U", &n, b, &n, w, work, &lwork, &info);
        }
        assert_int_equal(info, 0);
        cs_eigen_report rep;
        cs_error err;
        cs_status st = cs_eigen_lowest(e, s, generalized ? mass : NULL, NEV, vals, vecs, &rep, &err);
        if (st != CS_OK) fail_msg("cs_eigen_lowest: %s", err.message);
        double scale = fmax(fabs(w[0]), fabs(w[N - 1])), d[3];
        compare(s, generalized ? mass : NULL, NEV, vals, vecs, w, b, scale, d);
        printf("    %s %s: lowest %.10f .. %.10f (LAPACK %.10f .. %.10f), sigma %.4g, %d factorizations, "
               "%lld solves\n", generalized ? "generalized" : "standard", definite ? "definite" : "indefinite", vals[0],
               vals[NEV - 1], w[0], w[NEV - 1], rep.shift, rep.factorizations, (long long)rep.solves);
        assert_true(rep.shift < w[0]);
        CS_CHECK_REL("eigenvalues vs LAPACK (/ spectral radius)", d[0], 1e-13);
        CS_CHECK_REL("eigenvectors: 1 - |v . M v_LAPACK|", d[1], 1e-11);
        CS_CHECK_REL("residual |A v - lambda M v| / (|A| |v|)", d[2], 1e-12);
        cs_sparse_destroy(&s);
    }
    cs_eigen_destroy(&e);
    cs_free(a), cs_free(b), cs_free(w), cs_free(mass), cs_free(vecs), cs_free(work);
}

/* tridiag(−1, 2, −1) of order n (upper triangle). */
static cs_sparse *second_difference(int n)
{
    int64_t *r = cs_malloc(sizeof(int64_t) * 2 * (size_t)n), *c = cs_malloc(sizeof(int64_t) * 2 * (size_t)n), m = 0;
    for (int i = 0; i < n; ++i) {
        r[m] = i, c[m++] = i;
        if (i + 1 < n) r[m] = i, c[m++] = i + 1;
    }
    cs_sparse *s = cs_sparse_create(n, m, r, c, NULL);
    assert_non_null(s);
    for (int i = 0; i < n; ++i) {
        cs_sparse_add(s, i, i, 2.0);
        if (i + 1 < n) cs_sparse_add(s, i, i + 1, -1.0);
    }
    cs_free(r), cs_free(c);
    return s;
}

/* The second-difference matrix tridiag(−1, 2, −1) of order n: λ_k = 2 − 2 cos(kπ/(n + 1)),
 * v_k(i) ∝ sin(i k π/(n + 1)) (e.g. Strang, Computational Science and Engineering, §1.5), with
 * clustered lowest eigenvalues (λ_1 = 6e-5 on 400 unknowns); the solver keeps its pattern
 * analysis across solves of the same pattern and analyzes a new one anew. */
static void eigen_second_difference_closed_form(void **state)
{
    (void)state;
    enum { N = 400, NEV = 4 };
    cs_sparse *s = second_difference(N);
    cs_eigen *e = cs_eigen_create(NULL, NULL);
    double vals[NEV], *vecs = cs_malloc(sizeof(double) * N * NEV), worst = 0, worst_v = 0;
    cs_eigen_report rep;
    for (int pass = 0; pass < 2; ++pass) {
        assert_int_equal(cs_eigen_lowest(e, s, NULL, NEV, vals, vecs, &rep, NULL), CS_OK);
        for (int k = 0; k < NEV; ++k) {
            double th = (k + 1) * CS_PI / (N + 1), exact = 2 - 2 * cos(th), dot = 0, nn = 0;
            worst = fmax(worst, fabs(vals[k] - exact) / exact);
            for (int i = 0; i < N; ++i) {
                double si = sin((i + 1) * th);
                dot += si * vecs[(size_t)k * N + (size_t)i], nn += si * si;
            }
            worst_v = fmax(worst_v, 1 - fabs(dot) / sqrt(nn));
        }
        printf("    pass %d: lambda_1 %.15e (exact %.15e), %d restarts, %lld solves\n", pass, vals[0],
               2 - 2 * cos(CS_PI / (N + 1)), rep.restarts, (long long)rep.solves);
    }
    CS_CHECK_REL("lowest 4 eigenvalues (relative to each)", worst, 1e-9);
    CS_CHECK_REL("eigenvectors: 1 - |v . sin(i k pi / (n + 1))| / |sin|", worst_v, 1e-10);
    /* a smaller matrix (another pattern) after the first: analyzed anew */
    cs_sparse *small = cs_sparse_create(N / 2, 0, NULL, NULL, NULL);
    for (int i = 0; i < N / 2; ++i) cs_sparse_add(small, i, i, 1.0 + i);
    assert_int_equal(cs_eigen_lowest(e, small, NULL, 2, vals, NULL, &rep, NULL), CS_OK);
    printf("    diagonal 1 .. %d: lowest %.15g, %.15g\n", N / 2, vals[0], vals[1]);
    assert_true(fabs(vals[0] - 1) < 1e-12 && fabs(vals[1] - 2) < 1e-12);
    cs_sparse_destroy(&small);
    cs_sparse_destroy(&s);
    cs_eigen_destroy(&e);
    cs_free(vecs);
}

/* The cancel hook: asked before every application of the operator; stopping at the 10th question
 * of the second-difference problem (which needs many more) ends the solve with CS_NOT_CONVERGED,
 * report.cancelled, 9 solves and the values NaN; the solver solves again afterwards. */
static bool cancel_at_tenth(void *ctx)
{
    int *asked = ctx;
    return ++*asked >= 10;
}

static void eigen_cancel_hook(void **state)
{
    (void)state;
    enum { N = 400, NEV = 4 };
    cs_sparse *s = second_difference(N);
    int asked = 0;
    cs_eigen_def d = cs_eigen_def_default();
    d.cancel = cancel_at_tenth, d.cancel_ctx = &asked;
    cs_eigen *e = cs_eigen_create(&d, NULL);
    double vals[NEV];
    cs_eigen_report rep;
    cs_error err;
    assert_int_equal(cs_eigen_lowest(e, s, NULL, NEV, vals, NULL, &rep, &err), CS_NOT_CONVERGED);
    printf("    cancelled after %lld solves: %s\n", (long long)rep.solves, err.message);
    assert_true(rep.cancelled);
    assert_int_equal(asked, 10);
    assert_int_equal(rep.solves, 9);
    assert_true(isnan(vals[0]));
    cs_eigen_destroy(&e);
    e = cs_eigen_create(NULL, NULL);
    assert_int_equal(cs_eigen_lowest(e, s, NULL, NEV, vals, NULL, &rep, &err), CS_OK);
    printf("    uncancelled: %lld solves, lambda_1 %.15g\n", (long long)rep.solves, vals[0]);
    assert_false(rep.cancelled);
    assert_true(rep.solves > 10);
    CS_CHECK_REL("lambda_1 after a cancelled solve", fabs(vals[0] - (2 - 2 * cos(CS_PI / (N + 1)))) / vals[0], 1e-9);
    cs_eigen_destroy(&e);
    cs_sparse_destroy(&s);
}

/* Lowest vibrations of a straight cantilever (clamped first edge, 100 edges, L = 1 m) with the
 * lumped masses of cs_rod_lumped_mass, H v = ω² M v, against Euler–Bernoulli beam theory,
 * ω_n = (β_n L)² sqrt(EI / (ρA L⁴)), β_1 L = 1.87510, β_2 L = 4.69409 (Blevins, Formulas for
 * Natural Frequency and Mode Shape, 1979, Table 8-1; Timoshenko, Young & Weaver, Vibration
 * Problems in Engineering, §5.3). Anisotropic bending (B_vv = 4 B_uu) separates the two bending
 * planes: the four lowest modes are the first two of each plane (ω ∝ sqrt(EI)), well below torsion
 * and stretching. As in the static cantilever tests the clamp holds the first edge, so the free
 * length starts at its midpoint: L_b = L − h/2. */
static void eigen_cantilever_euler_bernoulli(void **state)
{
    (void)state;
    enum { NE = 100, NEV = 4 };
    const double L = 1.0, EIu = 1.0, EIv = 4.0, rhoA = 0.5, EA = 1e5, GJ = 1.5;
    cs_rod *rod = cs_test_straight_rod(NE, L, (cs_rod_edge_props){EA, {EIu, 0, EIv}, GJ, rhoA});
    cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
    assert_int_equal(cs_rod_problem_clamp(p, 0, NULL), CS_OK);
    cs_model m = cs_rod_problem_model(p);
    int64_t n = m.nvars;
    double *x = cs_malloc(sizeof(double) * (size_t)n), *mass = cs_malloc(sizeof(double) * (size_t)n);
    cs_rod_rest_state(rod, x);
    if (m.accept) assert_int_equal(m.accept(m.ctx, x, NULL), CS_OK);
    cs_sparse *h = m.hessian_pattern(m.ctx, NULL);
    assert_non_null(h);
    cs_sparse_zero(h);
    assert_int_equal(m.hessian(m.ctx, x, h, NULL), CS_OK);
    const bool *fixed = cs_rod_problem_fixed(p);
    bool *keep = cs_malloc(sizeof(bool) * (size_t)n);
    for (int64_t i = 0; i < n; ++i) keep[i] = !fixed[i];
    int64_t *map = NULL;
    cs_sparse *hf = cs_sparse_submatrix(h, keep, &map, NULL);
    assert_non_null(hf);
    cs_rod_lumped_mass(rod, false, mass);
    int64_t k = 0;
    for (int64_t i = 0; i < n; ++i)
        if (keep[i]) mass[k++] = mass[i];
    double vals[NEV];
    cs_eigen *e = cs_eigen_create(NULL, NULL);
    cs_eigen_report rep;
    cs_error err;
    cs_status st = cs_eigen_lowest(e, hf, mass, NEV, vals, NULL, &rep, &err);
    if (st != CS_OK) fail_msg("%s", err.message);
    const double Lb = L - 0.5 * L / NE, bl[2] = {1.8751040687, 4.6940911330};
    const double expect[NEV] = {bl[0] * bl[0] * sqrt(EIu / (rhoA * pow(Lb, 4))), bl[0] * bl[0] * sqrt(EIv / (rhoA * pow(Lb, 4))),
                                bl[1] * bl[1] * sqrt(EIu / (rhoA * pow(Lb, 4))), bl[1] * bl[1] * sqrt(EIv / (rhoA * pow(Lb, 4)))};
    double worst = 0;
    for (int c = 0; c < NEV; ++c) {
        double w = sqrt(vals[c]);
        printf("    mode %d: omega %.8f rad/s, Euler-Bernoulli %.8f (rel. %.2e)\n", c + 1, w, expect[c],
               (w - expect[c]) / expect[c]);
        worst = fmax(worst, fabs(w - expect[c]) / expect[c]);
    }
    printf("    %lld free variables, sigma %.3g, %d restarts, %lld solves, %.1f ms\n", (long long)hf->n, rep.shift,
           rep.restarts, (long long)rep.solves, 1e3 * rep.seconds);
    CS_CHECK_REL("cantilever frequencies vs Euler-Bernoulli (4 modes)", worst, 3e-4);
    cs_eigen_destroy(&e);
    cs_sparse_destroy(&hf), cs_sparse_destroy(&h);
    cs_free(map), cs_free(keep), cs_free(x), cs_free(mass);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
}

/* Bad arguments are refused with a message; an impossible shift search is a numerical error. */
static void eigen_invalid_input(void **state)
{
    (void)state;
    cs_eigen_def d = cs_eigen_def_default();
    cs_error err;
    d.tol = -1;
    assert_null(cs_eigen_create(&d, &err));
    printf("    %s\n", err.message);
    d = cs_eigen_def_default(), d.shift_growth = 1;
    assert_null(cs_eigen_create(&d, &err));
    cs_eigen *e = cs_eigen_create(NULL, &err);
    cs_sparse *s = cs_sparse_create(5, 0, NULL, NULL, NULL);
    for (int i = 0; i < 5; ++i) cs_sparse_add(s, i, i, 1.0 + i);
    double v[5], mass[5] = {1, 1, 0, 1, 1};
    assert_int_equal(cs_eigen_lowest(e, s, NULL, 0, v, NULL, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_eigen_lowest(e, s, NULL, 5, v, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_int_equal(cs_eigen_lowest(e, s, mass, 2, v, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "mass[2]"));
    s->values[0] = NAN;
    assert_int_equal(cs_eigen_lowest(e, s, NULL, 2, v, NULL, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_eigen_lowest(NULL, s, NULL, 2, v, NULL, NULL, &err), CS_ERR_INVALID);
    /* a shift search that cannot reach below the spectrum within max_shifts */
    s->values[0] = -1e300;
    cs_eigen_def few = cs_eigen_def_default();
    few.max_shifts = 3;
    cs_eigen *e3 = cs_eigen_create(&few, NULL);
    assert_int_equal(cs_eigen_lowest(e3, s, NULL, 2, v, NULL, NULL, &err), CS_ERR_NUMERIC);
    printf("    %s\n", err.message);
    /* still fine afterwards */
    s->values[0] = 1.0;
    assert_int_equal(cs_eigen_lowest(e, s, NULL, 2, v, NULL, NULL, &err), CS_OK);
    assert_true(fabs(v[0] - 1) < 1e-12 && fabs(v[1] - 2) < 1e-12);
    cs_eigen_destroy(&e3);
    cs_eigen_destroy(&e);
    assert_null(e);
    cs_eigen_destroy(&e);
    cs_sparse_destroy(&s);
}

int test_eigen_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(eigen_dense_against_lapack),
        cmocka_unit_test(eigen_second_difference_closed_form),
        cmocka_unit_test(eigen_cancel_hook),
        cmocka_unit_test(eigen_cantilever_euler_bernoulli),
        cmocka_unit_test(eigen_invalid_input),
    };
    return cmocka_run_group_tests_name("eigen", tests, NULL, NULL);
}
