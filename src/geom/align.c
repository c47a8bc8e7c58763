/* Comparing configurations of the same points (see include/cshell/align.h). */
#include <math.h>

#include "cshell/align.h"

/* Largest eigenvalue of a symmetric 4 x 4 matrix by cyclic Jacobi rotations. */
static double largest_eigenvalue4(double A[4][4])
{
    for (int sweep = 0; sweep < 50; ++sweep) {
        double off = 0;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j) off += A[i][j] * A[i][j];
        if (off < 1e-30) break;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j) {
                if (A[i][j] == 0) continue;
                double th = 0.5 * (A[j][j] - A[i][i]) / A[i][j];
                double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1)), c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 4; ++k) {
                    double aki = A[k][i], akj = A[k][j];
                    A[k][i] = c * aki - s * akj, A[k][j] = s * aki + c * akj;
                }
                for (int k = 0; k < 4; ++k) {
                    double aik = A[i][k], ajk = A[j][k];
                    A[i][k] = c * aik - s * ajk, A[j][k] = s * aik + c * ajk;
                }
            }
    }
    double m = A[0][0];
    for (int i = 1; i < 4; ++i) m = fmax(m, A[i][i]);
    return m;
}

double cs_aligned_rms(const double *a, const double *b, int64_t n)
{
    CS_ASSERT(n >= 0 && (n == 0 || (a && b)));
    if (n == 0) return 0;
    double ca[3] = {0}, cb[3] = {0}, S[3][3] = {{0}}, ss = 0;
    for (int64_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) ca[c] += a[3 * i + c] / (double)n, cb[c] += b[3 * i + c] / (double)n;
    for (int64_t i = 0; i < n; ++i)
        for (int r = 0; r < 3; ++r) {
            double x = a[3 * i + r] - ca[r], y = b[3 * i + r] - cb[r];
            ss += x * x + y * y;
            for (int c = 0; c < 3; ++c) S[r][c] += (b[3 * i + r] - cb[r]) * (a[3 * i + c] - ca[c]);
        }
    /* Horn's N (eq. 31 of the paper) from the cross-covariance S of b onto a. */
    double N[4][4] = {
        {S[0][0] + S[1][1] + S[2][2], S[1][2] - S[2][1], S[2][0] - S[0][2], S[0][1] - S[1][0]},
        {S[1][2] - S[2][1], S[0][0] - S[1][1] - S[2][2], S[0][1] + S[1][0], S[2][0] + S[0][2]},
        {S[2][0] - S[0][2], S[0][1] + S[1][0], -S[0][0] + S[1][1] - S[2][2], S[1][2] + S[2][1]},
        {S[0][1] - S[1][0], S[2][0] + S[0][2], S[1][2] + S[2][1], -S[0][0] - S[1][1] + S[2][2]},
    };
    double d2 = (ss - 2 * largest_eigenvalue4(N)) / (double)n;
    return sqrt(fmax(d2, 0.0));
}

double cs_relative_rms(const double *a, const double *b, int64_t n)
{
    CS_ASSERT(n >= 0 && (n == 0 || (a && b)));
    double s = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, dg = 0;
    for (int64_t j = 0; j < n; ++j) {
        const double *x = a + 3 * j, *y = b + 3 * j;
        for (int c = 0; c < 3; ++c) s += (x[c] - y[c]) * (x[c] - y[c]), lo[c] = fmin(lo[c], x[c]), hi[c] = fmax(hi[c], x[c]);
    }
    for (int c = 0; c < 3; ++c) dg += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return n > 0 && dg > 0 ? sqrt(s / (double)n / dg) : 0;
}
