/* cshell — natural cubic splines in the plane and their derivatives (see spline.h). */
#include "design/spline.h"

#include <math.h>
#include <string.h>

#include "cshell/base.h"

bool csi_spline_chord_knots(int64_t n, const double *y, double *u)
{
    u[0] = 0;
    for (int64_t i = 1; i < n; ++i) {
        double d = hypot(y[2 * i] - y[2 * i - 2], y[2 * i + 1] - y[2 * i - 1]);
        if (!(d > 0) || !isfinite(d)) return false;
        u[i] = u[i - 1] + d;
    }
    double L = u[n - 1];
    for (int64_t i = 1; i + 1 < n; ++i) u[i] /= L;
    u[n - 1] = 1.0;
    return true;
}

/* Unit chord e and length of chord k (points k, k+1). */
static double chord(const double *y, int64_t k, double e[2])
{
    e[0] = y[2 * k + 2] - y[2 * k], e[1] = y[2 * k + 3] - y[2 * k + 1];
    double d = hypot(e[0], e[1]);
    e[0] /= d, e[1] /= d;
    return d;
}

static double total_chord(int64_t n, const double *y)
{
    double L = 0, e[2];
    for (int64_t k = 0; k + 1 < n; ++k) L += chord(y, k, e);
    return L;
}

/* u_i = C_i / L: du_i = (dC_i - u_i dL) / L, dC_i = Σ_{k<i} e_k·(dy_{k+1} - dy_k), dL = dC_{n-1}. */
void csi_spline_chord_knots_jvp(int64_t n, const double *y, const double *dy, double *du)
{
    double L = total_chord(n, y), C = 0, dC = 0;
    du[0] = 0;
    for (int64_t k = 0; k + 1 < n; ++k) {
        double e[2];
        C += chord(y, k, e);
        dC += e[0] * (dy[2 * k + 2] - dy[2 * k]) + e[1] * (dy[2 * k + 3] - dy[2 * k + 1]);
        du[k + 1] = dC; /* dC_{k+1} for now */
    }
    double dL = dC;
    C = 0;
    for (int64_t k = 0; k + 2 < n; ++k) {
        double e[2];
        C += chord(y, k, e);
        du[k + 1] = (du[k + 1] - C / L * dL) / L;
    }
    du[n - 1] = 0; /* u_{n-1} = 1 identically */
}

void csi_spline_chord_knots_vjp(int64_t n, const double *y, const double *ubar, double *ybar)
{
    double L = total_chord(n, y), C = 0, Lbar = 0;
    /* Cbar_i = ubar_i / L for i = 1 .. n-2 (u_{n-1} is constant), Lbar = -Σ ubar_i C_i / L². */
    for (int64_t i = 1; i + 1 < n; ++i) {
        double e[2];
        C += chord(y, i - 1, e);
        Lbar -= ubar[i] * C / (L * L);
    }
    /* Chord k enters C_i for every i > k, and L. */
    double acc = Lbar;
    for (int64_t k = n - 2; k >= 0; --k) {
        if (k + 1 < n - 1) acc += ubar[k + 1] / L;
        double e[2];
        chord(y, k, e);
        ybar[2 * k + 2] += acc * e[0], ybar[2 * k + 3] += acc * e[1];
        ybar[2 * k] -= acc * e[0], ybar[2 * k + 1] -= acc * e[1];
    }
}

/* Solve T X = R in place for the interior rows 1 .. n-2 of X (2 columns), T the spline matrix
 * of knots u (symmetric, diagonally dominant: Thomas algorithm without pivoting). */
static void tridiag_solve(int64_t n, const double *u, double *X, double *work)
{
    int64_t m = n - 2;
    if (m <= 0) return;
    double *cp = work;
    for (int64_t r = 0; r < m; ++r) {
        int64_t i = r + 1;
        double hl = u[i] - u[i - 1], hr = u[i + 1] - u[i];
        double diag = (hl + hr) / 3, lower = hl / 6, upper = hr / 6;
        if (r > 0) {
            diag -= lower * cp[r - 1];
            X[2 * i] -= lower * X[2 * i - 2], X[2 * i + 1] -= lower * X[2 * i - 1];
        }
        cp[r] = upper / diag;
        X[2 * i] /= diag, X[2 * i + 1] /= diag;
    }
    for (int64_t r = m - 2; r >= 0; --r) {
        int64_t i = r + 1;
        X[2 * i] -= cp[r] * X[2 * i + 2], X[2 * i + 1] -= cp[r] * X[2 * i + 3];
    }
}

/* Periodic version: the rows 0 .. n-2 of the cyclic system (row 0 couples to row n-2 through the
 * closing chord, M_{n-1} = M_0), by the Sherman–Morrison correction of the Thomas algorithm
 * (Press et al., Numerical Recipes, "Cyclic tridiagonal systems"); X's row n-1 is set to its row 0. */
static void cyclic_solve(int64_t n, const double *u, double *X, double *work)
{
    int64_t m = n - 1;
    double *cp = work, *z = work + m;
    double hlast = u[n - 1] - u[n - 2], gamma = -(hlast + u[1] - u[0]) / 3, alpha = hlast / 6;
    for (int64_t r = 0; r < m; ++r) {
        double hl = r > 0 ? u[r] - u[r - 1] : hlast, hr = u[r + 1] - u[r];
        double diag = (hl + hr) / 3, lower = r > 0 ? hl / 6 : 0, upper = r + 1 < m ? hr / 6 : 0;
        double zr = r == 0 ? gamma : (r + 1 == m ? alpha : 0);
        if (r == 0) diag -= gamma;
        if (r + 1 == m) diag -= alpha * alpha / gamma;
        if (r > 0) {
            diag -= lower * cp[r - 1];
            X[2 * r] -= lower * X[2 * r - 2], X[2 * r + 1] -= lower * X[2 * r - 1];
            zr -= lower * z[r - 1];
        }
        cp[r] = upper / diag;
        X[2 * r] /= diag, X[2 * r + 1] /= diag, z[r] = zr / diag;
    }
    for (int64_t r = m - 2; r >= 0; --r) {
        X[2 * r] -= cp[r] * X[2 * r + 2], X[2 * r + 1] -= cp[r] * X[2 * r + 3];
        z[r] -= cp[r] * z[r + 1];
    }
    double vz = z[0] + alpha / gamma * z[m - 1];
    for (int c = 0; c < 2; ++c) {
        double f = (X[c] + alpha / gamma * X[2 * (m - 1) + c]) / (1 + vz);
        for (int64_t r = 0; r < m; ++r) X[2 * r + c] -= f * z[r];
        X[2 * (n - 1) + c] = X[c];
    }
}

/* Rows of the system: natural rows 1 .. n-2, periodic rows 0 .. n-2. Row i balances the chord
 * a → b before point i with the chord c → d after it (natural: a = i-1, b = c = i, d = i+1;
 * periodic row 0: the closing chord n-2 → n-1 before it). */
typedef struct spline_row {
    int64_t a, b, c, d;
    double hl, hr;
} spline_row;

static spline_row row_at(int64_t n, bool periodic, const double *u, int64_t i)
{
    spline_row w = {i - 1, i, i, i + 1, 0, 0};
    if (periodic && i == 0) w.a = n - 2, w.b = n - 1;
    w.hl = u[w.b] - u[w.a], w.hr = u[w.d] - u[w.c];
    return w;
}

static int64_t first_row(bool periodic) { return periodic ? 0 : 1; }

static void system_solve(int64_t n, bool periodic, const double *u, double *X, double *work)
{
    if (periodic) cyclic_solve(n, u, X, work);
    else tridiag_solve(n, u, X, work);
}

bool csi_spline_fit(int64_t n, bool periodic, const double *u, const double *y, double *M, double *work)
{
    for (int64_t i = 0; i + 1 < n; ++i)
        if (!(u[i + 1] > u[i])) return false;
    memset(M, 0, sizeof(double) * 2 * (size_t)n);
    for (int64_t i = first_row(periodic); i + 1 < n; ++i) {
        spline_row w = row_at(n, periodic, u, i);
        for (int c = 0; c < 2; ++c)
            M[2 * i + c] = (y[2 * w.d + c] - y[2 * w.c + c]) / w.hr - (y[2 * w.b + c] - y[2 * w.a + c]) / w.hl;
    }
    system_solve(n, periodic, u, M, work);
    return cs_all_finite(M, 2 * (size_t)n);
}

void csi_spline_fit_jvp(int64_t n, bool periodic, const double *u, const double *y, const double *M,
                        const double *du, const double *dy, double *dM, double *work)
{
    memset(dM, 0, sizeof(double) * 2 * (size_t)n);
    /* T dM = dr - dT M (differentiate T M = r). */
    for (int64_t i = first_row(periodic); i + 1 < n; ++i) {
        spline_row w = row_at(n, periodic, u, i);
        double dhl = du[w.b] - du[w.a], dhr = du[w.d] - du[w.c];
        for (int c = 0; c < 2; ++c) {
            double yl = y[2 * w.b + c] - y[2 * w.a + c], yr = y[2 * w.d + c] - y[2 * w.c + c];
            double dyl = dy[2 * w.b + c] - dy[2 * w.a + c], dyr = dy[2 * w.d + c] - dy[2 * w.c + c];
            double dr = dyr / w.hr - yr * dhr / (w.hr * w.hr) - dyl / w.hl + yl * dhl / (w.hl * w.hl);
            double dTM = dhl * (M[2 * w.a + c] / 6 + M[2 * i + c] / 3) + dhr * (M[2 * i + c] / 3 + M[2 * w.d + c] / 6);
            dM[2 * i + c] = dr - dTM;
        }
    }
    system_solve(n, periodic, u, dM, work);
}

void csi_spline_fit_vjp(int64_t n, bool periodic, const double *u, const double *y, const double *M,
                        const double *Mbar, double *ubar, double *ybar, double *work)
{
    if (n <= 2) return;
    /* λ = T⁻¹ Mbar (T symmetric; periodic: M_{n-1} = M_0 adds its adjoint to row 0); then r̄ = λ
     * and h̄ = -λᵀ ∂(T M)/∂h + λᵀ ∂r/∂h. */
    double *lam = work, *w2 = work + 2 * n;
    memset(lam, 0, sizeof(double) * 2 * (size_t)n);
    for (int64_t i = first_row(periodic); i + 1 < n; ++i) lam[2 * i] = Mbar[2 * i], lam[2 * i + 1] = Mbar[2 * i + 1];
    if (periodic) lam[0] += Mbar[2 * (n - 1)], lam[1] += Mbar[2 * (n - 1) + 1];
    system_solve(n, periodic, u, lam, w2);
    for (int64_t i = first_row(periodic); i + 1 < n; ++i) {
        spline_row w = row_at(n, periodic, u, i);
        double hl = w.hl, hr = w.hr, hlbar = 0, hrbar = 0;
        for (int c = 0; c < 2; ++c) {
            double l = lam[2 * i + c];
            double yl = y[2 * w.b + c] - y[2 * w.a + c], yr = y[2 * w.d + c] - y[2 * w.c + c];
            hlbar -= l * (M[2 * w.a + c] / 6 + M[2 * i + c] / 3);
            hrbar -= l * (M[2 * i + c] / 3 + M[2 * w.d + c] / 6);
            hrbar -= l * yr / (hr * hr);
            hlbar += l * yl / (hl * hl);
            ybar[2 * w.d + c] += l / hr, ybar[2 * w.c + c] -= l / hr;
            ybar[2 * w.b + c] -= l / hl, ybar[2 * w.a + c] += l / hl;
        }
        ubar[w.b] += hlbar, ubar[w.a] -= hlbar;
        ubar[w.d] += hrbar, ubar[w.c] -= hrbar;
    }
}

int64_t csi_spline_interval(int64_t n, const double *u, double t)
{
    int64_t lo = 0, hi = n - 1; /* u[lo] <= t < u[hi] after clamping */
    if (!(t > u[0])) return 0;
    if (!(t < u[n - 1])) return n - 2;
    while (hi - lo > 1) {
        int64_t mid = lo + (hi - lo) / 2;
        if (u[mid] <= t) lo = mid;
        else hi = mid;
    }
    return lo;
}

/* Local quantities of interval i at t: A, B, h and the partials S_A, S_B, S_h (2 each). */
typedef struct eval_local {
    double h, A, B, wA, wB; /* wA = h²/6 (A³ - A), wB likewise: weights of M_i, M_{i+1} */
    double SA[2], SB[2], Sh[2];
} eval_local;

static void eval_local_at(const double *u, const double *y, const double *M, int64_t i, double t, eval_local *e)
{
    double h = u[i + 1] - u[i], A = (u[i + 1] - t) / h, B = (t - u[i]) / h;
    e->h = h, e->A = A, e->B = B;
    e->wA = h * h / 6 * (A * A * A - A), e->wB = h * h / 6 * (B * B * B - B);
    for (int c = 0; c < 2; ++c) {
        double m0 = M[2 * i + c], m1 = M[2 * i + 2 + c];
        e->SA[c] = y[2 * i + c] + h * h / 6 * (3 * A * A - 1) * m0;
        e->SB[c] = y[2 * i + 2 + c] + h * h / 6 * (3 * B * B - 1) * m1;
        e->Sh[c] = h / 3 * ((A * A * A - A) * m0 + (B * B * B - B) * m1);
    }
}

void csi_spline_eval_on(const double *u, const double *y, const double *M, int64_t i, double t, double S[2],
                       double S1[2], double S2[2])
{
    eval_local e;
    eval_local_at(u, y, M, i, t, &e);
    for (int c = 0; c < 2; ++c) {
        double y0 = y[2 * i + c], y1 = y[2 * i + 2 + c], m0 = M[2 * i + c], m1 = M[2 * i + 2 + c];
        if (S) S[c] = e.A * y0 + e.B * y1 + e.wA * m0 + e.wB * m1;
        if (S1) S1[c] = (e.SB[c] - e.SA[c]) / e.h; /* dA/dt = -1/h, dB/dt = 1/h */
        if (S2) S2[c] = e.A * m0 + e.B * m1;
    }
}

void csi_spline_eval(int64_t n, const double *u, const double *y, const double *M, double t, double S[2],
                    double S1[2], double S2[2])
{
    csi_spline_eval_on(u, y, M, csi_spline_interval(n, u, t), t, S, S1, S2);
}

/* dA = (du_{i+1} - dt - A dh)/h, dB = (dt - du_i - B dh)/h, dh = du_{i+1} - du_i;
 * dS = S_A dA + S_B dB + S_h dh + A dy_i + B dy_{i+1} + wA dM_i + wB dM_{i+1}. */
void csi_spline_eval_jvp(const double *u, const double *y, const double *M, int64_t i, double t, double dt,
                        const double *du, const double *dy, const double *dM, double dS[2])
{
    eval_local e;
    eval_local_at(u, y, M, i, t, &e);
    double dh = du[i + 1] - du[i];
    double dA = (du[i + 1] - dt - e.A * dh) / e.h, dB = (dt - du[i] - e.B * dh) / e.h;
    for (int c = 0; c < 2; ++c)
        dS[c] = e.SA[c] * dA + e.SB[c] * dB + e.Sh[c] * dh + e.A * dy[2 * i + c] + e.B * dy[2 * i + 2 + c] +
                e.wA * dM[2 * i + c] + e.wB * dM[2 * i + 2 + c];
}

void csi_spline_eval_vjp(const double *u, const double *y, const double *M, int64_t i, double t,
                        const double Sbar[2], double *tbar, double *ubar, double *ybar, double *Mbar)
{
    eval_local e;
    eval_local_at(u, y, M, i, t, &e);
    double Abar = Sbar[0] * e.SA[0] + Sbar[1] * e.SA[1];
    double Bbar = Sbar[0] * e.SB[0] + Sbar[1] * e.SB[1];
    double hbar = Sbar[0] * e.Sh[0] + Sbar[1] * e.Sh[1];
    hbar -= (Abar * e.A + Bbar * e.B) / e.h;
    *tbar += (Bbar - Abar) / e.h;
    ubar[i + 1] += Abar / e.h + hbar;
    ubar[i] += -Bbar / e.h - hbar;
    for (int c = 0; c < 2; ++c) {
        ybar[2 * i + c] += e.A * Sbar[c], ybar[2 * i + 2 + c] += e.B * Sbar[c];
        Mbar[2 * i + c] += e.wA * Sbar[c], Mbar[2 * i + 2 + c] += e.wB * Sbar[c];
    }
}
