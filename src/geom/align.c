/* Comparing configurations of the same points (see include/cshell/align.h). */
#include <math.h>

#include "cshell/align.h"

/* Largest eigenvalue of a symmetric 4 x 4 matrix by cyclic Jacobi rotations, and (v not NULL) its
 * unit eigenvector: the columns of the accumulated rotations. */
static double largest_eigenpair4(double A[4][4], double v[4])
{
    double V[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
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
                    double vki = V[k][i], vkj = V[k][j];
                    V[k][i] = c * vki - s * vkj, V[k][j] = s * vki + c * vkj;
                }
                for (int k = 0; k < 4; ++k) {
                    double aik = A[i][k], ajk = A[j][k];
                    A[i][k] = c * aik - s * ajk, A[j][k] = s * aik + c * ajk;
                }
            }
    }
    int best = 0;
    for (int i = 1; i < 4; ++i)
        if (A[i][i] > A[best][best]) best = i;
    if (v)
        for (int k = 0; k < 4; ++k) v[k] = V[k][best];
    return A[best][best];
}

/* Horn's problem for b onto a: the centroids, the centred sum of squares and the largest
 * eigenpair of N (design note); returns the mean squared residual. */
static double horn(const double *a, const double *b, int64_t n, double ca[3], double cb[3], double quat[4])
{
    double S[3][3] = {{0}}, ss = 0;
    for (int c = 0; c < 3; ++c) ca[c] = cb[c] = 0;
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
    return fmax((ss - 2 * largest_eigenpair4(N, quat)) / (double)n, 0.0);
}

double cs_aligned_rms(const double *a, const double *b, int64_t n)
{
    CS_ASSERT(n >= 0 && (n == 0 || (a && b)));
    if (n == 0) return 0;
    double ca[3], cb[3];
    return sqrt(horn(a, b, n, ca, cb, NULL));
}

double cs_align_rigid(const double *a, const double *b, int64_t n, double R[9], double t[3])
{
    CS_ASSERT(n >= 0 && (n == 0 || (a && b)) && R && t);
    double ca[3] = {0, 0, 0}, cb[3] = {0, 0, 0}, q[4] = {1, 0, 0, 0}, d2 = n > 0 ? horn(a, b, n, ca, cb, q) : 0;
    /* the rotation of the unit quaternion (q0, q1, q2, q3) = (w, x, y, z), row-major */
    double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = w * w + x * x - y * y - z * z, R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z), R[4] = w * w - x * x + y * y - z * z, R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = w * w - x * x - y * y + z * z;
    for (int r = 0; r < 3; ++r) t[r] = ca[r] - (R[3 * r] * cb[0] + R[3 * r + 1] * cb[1] + R[3 * r + 2] * cb[2]);
    return sqrt(d2);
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
