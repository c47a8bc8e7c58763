/* Small 3-vector helpers (internal, header-only) and the discrete parallel transport.
 * Vectors are plain double[3]; functions write their result into the last argument,
 * which may alias an input. */
#ifndef CS_GEOM_VEC3_H
#define CS_GEOM_VEC3_H

#include <math.h>

#include "cshell/base.h"

static inline void v3_set(double o[3], double x, double y, double z) { o[0] = x; o[1] = y; o[2] = z; }
static inline void v3_copy(const double a[3], double o[3]) { o[0] = a[0]; o[1] = a[1]; o[2] = a[2]; }
static inline double v3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static inline double v3_norm(const double a[3]) { return sqrt(v3_dot(a, a)); }
static inline void v3_sub(const double a[3], const double b[3], double o[3])
{
    o[0] = a[0] - b[0]; o[1] = a[1] - b[1]; o[2] = a[2] - b[2];
}
static inline void v3_add(const double a[3], const double b[3], double o[3])
{
    o[0] = a[0] + b[0]; o[1] = a[1] + b[1]; o[2] = a[2] + b[2];
}
static inline void v3_scale(const double a[3], double s, double o[3]) { o[0] = s * a[0]; o[1] = s * a[1]; o[2] = s * a[2]; }
/* o = a + s b */
static inline void v3_axpy(const double a[3], double s, const double b[3], double o[3])
{
    o[0] = a[0] + s * b[0]; o[1] = a[1] + s * b[1]; o[2] = a[2] + s * b[2];
}
static inline void v3_cross(const double a[3], const double b[3], double o[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    o[0] = x; o[1] = y; o[2] = z;
}
/* Normalize in place; returns the original length. */
static inline double v3_normalize(double a[3])
{
    double n = v3_norm(a);
    if (n > 0) { a[0] /= n; a[1] /= n; a[2] /= n; }
    return n;
}
/* Some unit vector orthogonal to unit t (Gram-Schmidt on the least aligned axis). */
static inline void v3_any_orthogonal(const double t[3], double o[3])
{
    int k = 0;
    for (int i = 1; i < 3; ++i) if (fabs(t[i]) < fabs(t[k])) k = i;
    double e[3] = {0, 0, 0};
    e[k] = 1;
    v3_axpy(e, -v3_dot(e, t), t, o);
    v3_normalize(o);
}
/* Discrete parallel transport (Bergou 2008 §4.2): the minimal rotation taking unit a to
 * unit b, applied to v: P v = (a·b) v + (a×b)×v + ((a×b)·v)/(1+a·b) (a×b).
 * Undefined for b = -a: callers reject antiparallel tangents before calling. */
static inline void v3_transport(const double a[3], const double b[3], const double v[3], double o[3])
{
    double c[3], cv[3];
    v3_cross(a, b, c);
    double ab = v3_dot(a, b);
    v3_cross(c, v, cv);
    double k = v3_dot(c, v) / (1.0 + ab);
    double r[3];
    for (int i = 0; i < 3; ++i) r[i] = ab * v[i] + cv[i] + k * c[i];
    v3_copy(r, o);
}
/* Signed angle from u to v about axis n (u, v orthogonal to unit n). */
static inline double v3_signed_angle(const double u[3], const double v[3], const double n[3])
{
    double w[3];
    v3_cross(u, v, w);
    return atan2(v3_dot(w, n), v3_dot(u, v));
}
/* Rotate v about unit axis k by angle a (Rodrigues). */
static inline void v3_rotate(const double k[3], double a, const double v[3], double o[3])
{
    double c = cos(a), s = sin(a), kv[3];
    v3_cross(k, v, kv);
    double d = v3_dot(k, v) * (1 - c), r[3];
    for (int i = 0; i < 3; ++i) r[i] = c * v[i] + s * kv[i] + d * k[i];
    v3_copy(r, o);
}

#endif
