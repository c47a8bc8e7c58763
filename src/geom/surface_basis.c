/* B-spline basis functions with derivatives (header: surface_basis.h). */
#include <string.h>

#include "geom/surface_basis.h"

int64_t csi_bspline_span(const double *t, int p, int64_t n, double u)
{
    if (u >= t[n]) { /* the end of the domain belongs to the last span that is not empty */
        int64_t k = n - 1;
        while (k > p && !(t[k + 1] > t[k])) --k;
        return k;
    }
    int64_t lo = p, hi = n; /* t[lo] <= u < t[hi] */
    while (hi - lo > 1) {
        int64_t mid = lo + (hi - lo) / 2;
        if (u < t[mid]) hi = mid;
        else lo = mid;
    }
    return lo;
}

void csi_bspline_basis(const double *t, int p, int64_t k, double u, int order,
                       double N[3][CS_SURFACE_MAX_DEGREE + 1])
{
    /* tab[d][r] = N_{k-d+r,d}(u), r = 0..d: the Cox–de Boor recurrence (The NURBS Book eq. 2.5)
     *   N_{i,d} = (u - t_i)/(t_{i+d} - t_i) N_{i,d-1} + (t_{i+d+1} - u)/(t_{i+d+1} - t_{i+1}) N_{i+1,d-1}
     * with a term dropped where its knot difference is zero (its function vanishes there) */
    double tab[CS_SURFACE_MAX_DEGREE + 1][CS_SURFACE_MAX_DEGREE + 1];
    tab[0][0] = 1;
    for (int d = 1; d <= p; ++d)
        for (int r = 0; r <= d; ++r) {
            int64_t i = k - d + r;
            double left = r >= 1 ? tab[d - 1][r - 1] : 0, right = r < d ? tab[d - 1][r] : 0;
            double a = t[i + d] - t[i], b = t[i + d + 1] - t[i + 1];
            tab[d][r] = (a > 0 ? (u - t[i]) / a * left : 0) + (b > 0 ? (t[i + d + 1] - u) / b * right : 0);
        }
    memset(N, 0, sizeof(double) * 3 * (CS_SURFACE_MAX_DEGREE + 1));
    for (int r = 0; r <= p; ++r) N[0][r] = tab[p][r];
    /* derivatives (eq. 2.10): N^(m)_{i,p} = p!/(p-m)! Σ_j a_{m,j} N_{i+j,p-m} with a_{0,0} = 1,
     *   a_{m,j} = (a_{m-1,j} - a_{m-1,j-1}) / (t_{i+p+j-m+1} - t_{i+j})   (a_{m-1,-1} = a_{m-1,m} = 0)
     * and a coefficient over a zero knot difference set to 0 (its function vanishes identically) */
    for (int r = 0; r <= p; ++r) {
        int64_t i = k - p + r;
        double a[3][3] = {{1, 0, 0}, {0, 0, 0}, {0, 0, 0}}, fac = 1;
        for (int m = 1; m <= order && m <= p; ++m) {
            fac *= p - m + 1;
            double sum = 0;
            int deg = p - m;
            for (int j = 0; j <= m; ++j) {
                double prev = (j < m ? a[m - 1][j] : 0) - (j > 0 ? a[m - 1][j - 1] : 0);
                double h = t[i + p + j - m + 1] - t[i + j];
                a[m][j] = h > 0 ? prev / h : 0;
                int64_t idx = i + j - (k - deg); /* position of N_{i+j,deg} in tab[deg] */
                if (idx >= 0 && idx <= deg) sum += a[m][j] * tab[deg][idx];
            }
            N[m][r] = fac * sum;
        }
    }
}
