/* The axial couple's potential on one edge (src/rod/axial_couple.h). */
#include <math.h>
#include <string.h>

#include "cshell/base.h"
#include "geom/vec3.h"
#include "rod/axial_couple.h"

void csi_axial_couple_init(csi_axial_couple *c, double w, const double m[3], const double t[3])
{
    memset(c, 0, sizeof *c);
    double perp[3];
    c->mpar = w * v3_dot(m, t);
    v3_axpy(m, -v3_dot(m, t), t, perp);
    double n = v3_norm(perp);
    c->mperp = w * n;
    v3_copy(t, c->p);
    if (n > 0) {
        v3_scale(perp, 1.0 / n, perp);
        v3_cross(perp, t, c->q);
    }
}

double csi_axial_couple_angle(const csi_axial_couple *c, const double e[3], double *X, double *Y)
{
    *X = v3_dot(c->p, e), *Y = v3_dot(c->q, e);
    double phi = atan2(*Y, *X);
    return phi + 2 * CS_PI * round((c->phi - phi) / (2 * CS_PI));
}

void csi_axial_couple_gradient(const csi_axial_couple *c, double X, double Y, double ge[3])
{
    double r2 = X * X + Y * Y;
    for (int a = 0; a < 3; ++a) ge[a] = r2 > 0 ? c->mperp * (X * c->q[a] - Y * c->p[a]) / r2 : 0.0;
}

void csi_axial_couple_hessian(const csi_axial_couple *c, double X, double Y, double H[9])
{
    double r2 = X * X + Y * Y, s = r2 > 0 ? c->mperp / (r2 * r2) : 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            H[3 * i + j] = s * (2 * X * Y * (c->p[i] * c->p[j] - c->q[i] * c->q[j]) +
                                (Y * Y - X * X) * (c->p[i] * c->q[j] + c->q[i] * c->p[j]));
}
