/* cshell — natural and periodic cubic splines in the plane, with hand-written forward (JVP) and reverse
 * (VJP) derivatives of every stage (thesis §3.3, Appendix A.4; docs/equations.md "Splines",
 * "Constant-speed reparameterization").
 *
 * Design note. A spline is n >= 2 points y_i ∈ R² (2n doubles, xy interleaved) at strictly
 * increasing knots u_i, with second derivatives M_i (2n) from the natural end conditions
 * M_0 = M_{n-1} = 0. On [u_i, u_{i+1}], h = u_{i+1} - u_i, A = (u_{i+1} - t)/h, B = 1 - A:
 *   S(t) = A y_i + B y_{i+1} + h²/6 [(A³ - A) M_i + (B³ - B) M_{i+1}]          (Farin 2002)
 * and C² continuity gives, for i = 1 .. n-2, the symmetric tridiagonal system
 *   h_{i-1} M_{i-1}/6 + (h_{i-1} + h_i) M_i/3 + h_i M_{i+1}/6 = (y_{i+1}-y_i)/h_i - (y_i-y_{i-1})/h_{i-1}.
 * Periodic splines (closed curves) take the same rows at every point, point 0 included, with the
 * closing interval [u_{n-2}, u_{n-1}] (y_{n-1} = y_0) on its left and M_{n-1} = M_0: a cyclic
 * tridiagonal system.
 * Chord knots: u_i = C_i / C_{n-1}, C_i the cumulative chord length (Appendix A.4's s̃_i).
 *
 * Every stage has a _jvp (tangents in, tangents out) and a _vjp (adjoints accumulated with +=)
 * written by hand; the interval of an evaluation is an input of the derivatives, so they
 * differentiate the map as evaluated (piecewise smooth in t). Internal module (prefix
 * csi_spline_), used by src/design/design.c; no allocation: callers pass work arrays. */
#ifndef CSHELL_DESIGN_SPLINE_H
#define CSHELL_DESIGN_SPLINE_H

#include <stdbool.h>
#include <stdint.h>

/* Knots at normalized cumulative chord length (u_0 = 0, u_{n-1} = 1); false when two
 * consecutive points coincide (zero chord). */
bool csi_spline_chord_knots(int64_t n, const double *y, double *u);
/* du from dy (n entries out). */
void csi_spline_chord_knots_jvp(int64_t n, const double *y, const double *dy, double *du);
/* ybar += (∂u/∂y)ᵀ ubar. */
void csi_spline_chord_knots_vjp(int64_t n, const double *y, const double *ubar, double *ybar);

/* Second derivatives M (2n) of the spline through y at knots u: natural, or periodic (a closed
 * curve: y_{n-1} = y_0 given by the caller, the C² conditions also at point 0 through the closing
 * interval, M_{n-1} = M_0; n >= 3); work holds 4n doubles (also for _jvp, _vjp).
 * False when the knots are not strictly increasing or a value is not finite. */
bool csi_spline_fit(int64_t n, bool periodic, const double *u, const double *y, double *M, double *work);
/* dM (2n) from du, dy at a fitted spline (u, y, M). */
void csi_spline_fit_jvp(int64_t n, bool periodic, const double *u, const double *y, const double *M,
                        const double *du, const double *dy, double *dM, double *work);
/* ubar += (∂M/∂u)ᵀ Mbar, ybar += (∂M/∂y)ᵀ Mbar (Mbar 2n; natural: its end rows ignored). */
void csi_spline_fit_vjp(int64_t n, bool periodic, const double *u, const double *y, const double *M,
                        const double *Mbar, double *ubar, double *ybar, double *work);

/* Interval i (0 .. n-2) with u_i <= t < u_{i+1}, clamped to the ends. */
int64_t csi_spline_interval(int64_t n, const double *u, double t);
/* Position, first and second derivative at t on interval i (any output may be NULL). */
void csi_spline_eval_on(const double *u, const double *y, const double *M, int64_t i, double t, double S[2],
                       double S1[2], double S2[2]);
/* Same, locating the interval. */
void csi_spline_eval(int64_t n, const double *u, const double *y, const double *M, double t, double S[2],
                    double S1[2], double S2[2]);
/* dS at t on interval i for tangents dt, du, dy, dM (full arrays, only entries i, i+1 read). */
void csi_spline_eval_jvp(const double *u, const double *y, const double *M, int64_t i, double t, double dt,
                        const double *du, const double *dy, const double *dM, double dS[2]);
/* Adjoint of csi_spline_eval_jvp: *tbar, ubar, ybar, Mbar += ... for the output adjoint Sbar. */
void csi_spline_eval_vjp(const double *u, const double *y, const double *M, int64_t i, double t,
                        const double Sbar[2], double *tbar, double *ubar, double *ybar, double *Mbar);

#endif
