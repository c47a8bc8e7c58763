/* Least-squares fit of a polynomial B-spline patch to a grid of samples (cshell/surface.h): clamped
 * uniform knots, the samples at uniform parameters; the tensor-product problem
 * min_P ‖A_u P A_vᵀ − X‖² separates into normal equations along u (one per sample row) and then
 * along v (one per control column), each a small SPD system (LAPACK Cholesky). */
#include <math.h>
#include <string.h>

#include "geom/surface_basis.h"
#include "geom/vec3.h"

extern void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
extern void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a, const int *lda, double *b,
                    const int *ldb, int *info);

/* Largest fit: control points and samples per direction, samples in all (the dense collocation
 * matrix of one direction stays below 100 MB). */
#define FIT_MAX_CONTROL 1000
#define FIT_MAX_SAMPLES_DIR 10000
#define FIT_MAX_SAMPLES 4000000

cs_surface_fit_def cs_surface_fit_def_default(void)
{
    cs_surface_fit_def d;
    memset(&d, 0, sizeof d);
    d.degree[0] = d.degree[1] = 3;
    d.ncontrol[0] = d.ncontrol[1] = 8;
    return d;
}

/* Clamped uniform knots of n control points of degree p: p + 1 zeros, (n - p - 1) interior
 * knots at k/(n - p), p + 1 ones. */
static void uniform_knots(int p, int64_t n, double *t)
{
    for (int64_t k = 0; k < n + p + 1; ++k) {
        int64_t r = k - p;
        t[k] = r <= 0 ? 0.0 : (r >= n - p ? 1.0 : (double)r / (double)(n - p));
    }
}

/* The m × n collocation matrix A (column-major, A[c m + i] = N_c(u_i), u_i = i/(m - 1)) and the
 * Cholesky factor of AᵀA (n × n, lower). False when AᵀA is not positive definite. */
static bool normal_factor(const double *t, int p, int64_t n, int64_t m, double *A, double *G)
{
    memset(A, 0, sizeof(double) * (size_t)(m * n));
    for (int64_t i = 0; i < m; ++i) {
        double u = (double)i / (double)(m - 1), N[3][CS_SURFACE_MAX_DEGREE + 1];
        int64_t k = csi_bspline_span(t, p, n, u);
        csi_bspline_basis(t, p, k, u, 0, N);
        for (int r = 0; r <= p; ++r) A[(k - p + r) * m + i] = N[0][r];
    }
    for (int64_t a = 0; a < n; ++a)
        for (int64_t b = 0; b < n; ++b) {
            double s = 0;
            for (int64_t i = 0; i < m; ++i) s += A[a * m + i] * A[b * m + i];
            G[b * n + a] = s;
        }
    int nn = (int)n, info = 0;
    dpotrf_("L", &nn, G, &nn, &info);
    return info == 0;
}

/* Solve the least-squares problems of `count` right-hand sides along one direction:
 * out[r] (n points, stride 3 out_stride) from the m samples in[r] (stride 3 in_stride). */
static void solve_rows(const double *A, const double *G, int64_t n, int64_t m, int64_t count, const double *in,
                       int64_t in_row, int64_t in_step, double *out, int64_t out_row, int64_t out_step, double *rhs)
{
    for (int64_t r = 0; r < count; ++r) {
        for (int64_t a = 0; a < n; ++a)
            for (int c = 0; c < 3; ++c) {
                double s = 0;
                for (int64_t i = 0; i < m; ++i) s += A[a * m + i] * in[3 * (r * in_row + i * in_step) + c];
                rhs[c * n + a] = s;
            }
        int nn = (int)n, three = 3, info = 0;
        dpotrs_("L", &nn, &three, G, &nn, rhs, &nn, &info);
        for (int64_t a = 0; a < n; ++a)
            for (int c = 0; c < 3; ++c) out[3 * (r * out_row + a * out_step) + c] = rhs[c * n + a];
    }
}

cs_surface *cs_surface_fit(const cs_surface_fit_def *def, double *max_error, cs_error *err)
{
    if (!def || !def->samples) {
        cs_error_set(err, CS_ERR_INVALID, "surface fit: no samples");
        return NULL;
    }
    int64_t m[2] = {def->nsamples[0], def->nsamples[1]}, n[2] = {def->ncontrol[0], def->ncontrol[1]};
    const int *p = def->degree;
    for (int d = 0; d < 2; ++d) {
        if (m[d] < 2 || m[d] > FIT_MAX_SAMPLES_DIR || p[d] < 1 || p[d] > CS_SURFACE_MAX_DEGREE || n[d] <= p[d] ||
            n[d] > m[d] || n[d] > FIT_MAX_CONTROL) {
            cs_error_set(err, CS_ERR_INVALID,
                         "surface fit: along %s: %lld samples, degree %d, %lld control points (needs 2..%d samples, "
                         "degree 1..%d, degree < control points <= min(samples, %d))", d ? "v" : "u", (long long)m[d],
                         p[d], (long long)n[d], FIT_MAX_SAMPLES_DIR, CS_SURFACE_MAX_DEGREE, FIT_MAX_CONTROL);
            return NULL;
        }
    }
    if (m[0] * m[1] > FIT_MAX_SAMPLES) {
        cs_error_set(err, CS_ERR_INVALID, "surface fit: more than %d samples", FIT_MAX_SAMPLES);
        return NULL;
    }
    for (int64_t k = 0; k < 3 * m[0] * m[1]; ++k)
        if (!(fabs(def->samples[k]) <= 1e150)) {
            cs_error_set(err, CS_ERR_INVALID, "surface fit: sample %lld has a coordinate that is not finite or beyond 1e150",
                         (long long)(k / 3));
            return NULL;
        }
    double *t[2], *A[2], *G[2];
    size_t nt[2];
    for (int d = 0; d < 2; ++d) {
        nt[d] = (size_t)(n[d] + p[d] + 1);
        t[d] = cs_malloc(sizeof(double) * nt[d]);
        A[d] = cs_malloc(sizeof(double) * (size_t)(m[d] * n[d]));
        G[d] = cs_malloc(sizeof(double) * (size_t)(n[d] * n[d]));
    }
    double *Z = cs_malloc(sizeof(double) * 3 * (size_t)(m[1] * n[0]));
    double *P = cs_malloc(sizeof(double) * 3 * (size_t)(n[0] * n[1]));
    int64_t nmax = n[0] > n[1] ? n[0] : n[1];
    double *rhs = cs_malloc(sizeof(double) * 3 * (size_t)nmax);
    cs_surface *s = NULL;
    if (!t[0] || !t[1] || !A[0] || !A[1] || !G[0] || !G[1] || !Z || !P || !rhs) {
        cs_error_set(err, CS_ERR_NOMEM, "surface fit: out of memory");
        goto done;
    }
    for (int d = 0; d < 2; ++d) {
        uniform_knots(p[d], n[d], t[d]);
        if (!normal_factor(t[d], p[d], n[d], m[d], A[d], G[d])) {
            cs_error_set(err, CS_ERR_NUMERIC, "surface fit: the normal equations along %s are singular", d ? "v" : "u");
            goto done;
        }
    }
    /* along u: sample row j (samples j m_u + i) -> Z row j (n_u points); along v: control column
     * a (Z entries j n_u + a) -> P column a (points b n_u + a) */
    solve_rows(A[0], G[0], n[0], m[0], m[1], def->samples, m[0], 1, Z, n[0], 1, rhs);
    solve_rows(A[1], G[1], n[1], m[1], n[0], Z, 1, n[0], P, 1, n[0], rhs);
    cs_surface_def sd = cs_surface_def_default();
    for (int d = 0; d < 2; ++d) sd.degree[d] = p[d], sd.ncontrol[d] = n[d], sd.knots[d] = t[d];
    sd.points = P;
    s = cs_surface_create(&sd, err);
    if (s && max_error) {
        double e = 0;
        for (int64_t j = 0; j < m[1]; ++j)
            for (int64_t i = 0; i < m[0]; ++i) {
                double x[3], dx[3];
                cs_surface_position(s, (double)i / (double)(m[0] - 1), (double)j / (double)(m[1] - 1), x);
                v3_sub(x, def->samples + 3 * (j * m[0] + i), dx);
                e = fmax(e, v3_norm(dx));
            }
        *max_error = e;
    }
done:
    for (int d = 0; d < 2; ++d) cs_free(t[d]), cs_free(A[d]), cs_free(G[d]);
    cs_free(Z);
    cs_free(P);
    cs_free(rhs);
    return s;
}
