/* B-spline basis functions and their derivatives (Piegl & Tiller, The NURBS Book, §2.2–2.3),
 * shared by the surface evaluation (surface.c) and the least-squares fit (surface_fit.c). */
#ifndef CS_GEOM_SURFACE_BASIS_H
#define CS_GEOM_SURFACE_BASIS_H

#include <stdint.h>

#include "cshell/surface.h"

/* The span k of u in a knot vector t of n control points of degree p whose domain [t_p, t_n] is
 * [0, 1]: t_k <= u < t_{k+1} with p <= k < n, and for u >= 1 the last non-empty span. */
int64_t csi_bspline_span(const double *t, int p, int64_t n, double u);
/* The p + 1 basis functions N_{k-p+r,p} (r = 0..p) that are non-zero on span k, and their
 * derivatives up to order `order` (0..2): N[m][r] = d^m N_{k-p+r,p} / du^m at u (derivatives of
 * order above p are 0). */
void csi_bspline_basis(const double *t, int p, int64_t k, double u, int order,
                       double N[3][CS_SURFACE_MAX_DEGREE + 1]);

#endif
