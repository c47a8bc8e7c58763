/* cshell — comparing two configurations of the same points: how far apart they are, once a rigid
 * motion is factored out (e.g. two equilibria of a linkage, cshell/states.h) or as they are (e.g.
 * a design and its kit of parts deployed, cshell/kit.h).
 *
 * Design note. The best rotation R (proper: no mirroring) and translation t of b onto a minimize
 * Σ |a_i − (R b_i + t)|²; t matches the centroids and the optimal R is the unit quaternion of the
 * largest eigenvalue λ of Horn's symmetric 4 x 4 matrix N of the centred cross-covariance
 * (B. K. P. Horn, "Closed-form solution of absolute orientation using unit quaternions", J. Opt.
 * Soc. Am. A 4, 1987, eq. 29–31), so that the residual is Σ|a_i|² + Σ|b_i|² − 2 λ (centred). Only λ
 * is needed for the distance, found by cyclic Jacobi rotations of N; the motion itself takes its
 * eigenvector, accumulated by the same rotations. */
#ifndef CSHELL_ALIGN_H
#define CSHELL_ALIGN_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The rms distance of the n points a and b (3 n coordinates each) after the rigid motion that best
 * aligns b onto a (design note); 0 for n = 0. */
double cs_aligned_rms(const double *a, const double *b, int64_t n);
/* The rigid motion that best aligns b onto a (design note): R (3 x 3, row-major, proper) and t with
 * a_i ≈ R b_i + t; returns the rms distance after it (as cs_aligned_rms). n = 0: the identity. */
double cs_align_rigid(const double *a, const double *b, int64_t n, double R[9], double t[3]);
/* The rms distance of the n points a and b as they are (no alignment) over the diagonal of a's
 * bounding box: sqrt(Σ|a_i − b_i|² / n) / diag; 0 for n = 0 or a zero diagonal. */
double cs_relative_rms(const double *a, const double *b, int64_t n);

#ifdef __cplusplus
}
#endif
#endif
