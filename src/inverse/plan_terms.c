/* The planarization's geometric terms (thesis eq. 3.7–3.9, 3.11) and its quadrilateral constraint
 * (eq. A.1), with their gradients (cshell/planarize.h, design note). */
#include <math.h>
#include <string.h>

#include "geom/vec3.h"
#include "inverse/planarize_internal.h"

bool csi_plan_surface(cs_planarize *p, const double *x)
{
    const double *uv = x + 2 * p->nj;
    for (int64_t j = 0; j < p->nj; ++j) {
        csi_plan_point *q = &p->pts[j];
        cs_surface_eval(p->surface, uv[2 * j], uv[2 * j + 1], &q->s);
        double N[3];
        v3_cross(q->s.Su, q->s.Sv, N);
        q->len = v3_norm(N);
        if (!(q->len > 0) || !isfinite(q->len)) return false;
        v3_scale(N, 1 / q->len, q->n);
        v3_copy(q->s.S, p->cbar + 3 * j);
    }
    return true;
}

double csi_plan_angle2(const double a[2], const double b[2])
{
    return atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]);
}

void csi_plan_flat_angles(const cs_planarize *p, const double *x, double *out)
{
    for (int64_t k = 0; k < p->na; ++k) {
        const int64_t *o = p->angles + 5 * k;
        double a[2] = {x[2 * o[2]] - x[2 * o[1]], x[2 * o[2] + 1] - x[2 * o[1] + 1]};
        double b[2] = {x[2 * o[4]] - x[2 * o[3]], x[2 * o[4] + 1] - x[2 * o[3] + 1]};
        out[k] = csi_plan_angle2(a, b);
    }
}

/* E_len (eq. 3.7). */
static double length_term(const cs_planarize *p, const double *x, double *gflat, double *gbar)
{
    double w = p->def.w_len / (p->l0 * p->l0), e = 0;
    for (int64_t k = 0; k < p->ne; ++k) {
        int64_t a = p->edges[2 * k], b = p->edges[2 * k + 1];
        double df[2] = {x[2 * b] - x[2 * a], x[2 * b + 1] - x[2 * a + 1]}, ds[3];
        v3_sub(p->cbar + 3 * b, p->cbar + 3 * a, ds);
        double lf = hypot(df[0], df[1]), ls = v3_norm(ds), d = lf - ls;
        e += 0.5 * w * d * d;
        if (!gflat) continue;
        for (int i = 0; i < 2 && lf > 0; ++i) gflat[2 * b + i] += w * d * df[i] / lf, gflat[2 * a + i] -= w * d * df[i] / lf;
        for (int i = 0; i < 3 && ls > 0; ++i) gbar[3 * b + i] -= w * d * ds[i] / ls, gbar[3 * a + i] += w * d * ds[i] / ls;
    }
    return e;
}

/* The opening-angle increment of quadrilateral q (eq. 3.9): the signed angle at corner 1 on the
 * surface (about the normal there) minus the one in the plane; with g not NULL, its gradient:
 * g[0..5] flat corners 1, 2, 4 (x, y), g[6..14] deployed corners 1, 2, 4, g[15..16] (u_1, v_1)
 * through the normal. */
static double angle_increment(const cs_planarize *p, const double *x, int64_t q, double *g)
{
    const int64_t *o = p->quads + 4 * q;
    int64_t j1 = o[0], j2 = o[1], j4 = o[3];
    double fa[2] = {x[2 * j2] - x[2 * j1], x[2 * j2 + 1] - x[2 * j1 + 1]};
    double fb[2] = {x[2 * j4] - x[2 * j1], x[2 * j4 + 1] - x[2 * j1 + 1]};
    double flat = csi_plan_angle2(fa, fb);
    double a[3], b[3], axb[3];
    v3_sub(p->cbar + 3 * j2, p->cbar + 3 * j1, a);
    v3_sub(p->cbar + 3 * j4, p->cbar + 3 * j1, b);
    v3_cross(a, b, axb);
    const csi_plan_point *P = &p->pts[j1];
    double Y = v3_dot(axb, P->n), X = v3_dot(a, b), deployed = atan2(Y, X);
    if (g) {
        double la = fa[0] * fa[0] + fa[1] * fa[1], lb = fb[0] * fb[0] + fb[1] * fb[1];
        /* ∂(arg b − arg a): −(−a_y, a_x)/|a|² and (−b_y, b_x)/|b|², with the minus of the increment */
        double ga[2] = {-fa[1] / la, fa[0] / la}, gb[2] = {fb[1] / lb, -fb[0] / lb};
        for (int i = 0; i < 2; ++i) g[2 + i] = ga[i], g[4 + i] = gb[i], g[i] = -ga[i] - gb[i];
        /* atan2(Y, X): (X ∂Y − Y ∂X)/(X² + Y²), ∂Y/∂a = b × n, ∂Y/∂b = n × a, ∂Y/∂n = a × b */
        double s = 1 / (X * X + Y * Y), bn[3], na[3];
        v3_cross(b, P->n, bn);
        v3_cross(P->n, a, na);
        for (int i = 0; i < 3; ++i) {
            double da = s * (X * bn[i] - Y * b[i]), db = s * (X * na[i] - Y * a[i]);
            g[9 + i] = da, g[12 + i] = db, g[6 + i] = -da - db;
        }
        /* the normal n = N/|N|, N = S_u × S_v: ∂n = (I − n nᵀ) ∂N / |N| */
        double gn[3], t[3], dN[2][3];
        v3_scale(axb, s * X / P->len, gn);
        v3_axpy(gn, -v3_dot(gn, P->n), P->n, gn);
        v3_cross(P->s.Suu, P->s.Sv, dN[0]), v3_cross(P->s.Su, P->s.Suv, t), v3_add(dN[0], t, dN[0]);
        v3_cross(P->s.Suv, P->s.Sv, dN[1]), v3_cross(P->s.Su, P->s.Svv, t), v3_add(dN[1], t, dN[1]);
        g[15] = v3_dot(gn, dN[0]), g[16] = v3_dot(gn, dN[1]);
    }
    return deployed - flat;
}

/* E_α (eq. 3.8): w_α/2 times the variance of the increments over the quadrilaterals. */
static double angle_term(const cs_planarize *p, const double *x, double *gflat, double *gbar, double *guv)
{
    if (p->nq == 0) return 0;
    double mean = 0, var = 0, Q = (double)p->nq;
    for (int64_t q = 0; q < p->nq; ++q) mean += angle_increment(p, x, q, NULL) / Q;
    for (int64_t q = 0; q < p->nq; ++q) {
        double g[17], d = angle_increment(p, x, q, gflat ? g : NULL) - mean;
        var += d * d / Q;
        if (!gflat) continue;
        /* Σ (Δ_q − m) = 0: the mean's derivative drops out */
        double f = p->def.w_alpha * d / Q;
        const int64_t *o = p->quads + 4 * q, c[3] = {o[0], o[1], o[3]};
        for (int k = 0; k < 3; ++k) {
            for (int i = 0; i < 2; ++i) gflat[2 * c[k] + i] += f * g[2 * k + i];
            for (int i = 0; i < 3; ++i) gbar[3 * c[k] + i] += f * g[6 + 3 * k + i];
        }
        guv[2 * o[0]] += f * g[15], guv[2 * o[0] + 1] += f * g[16];
    }
    return 0.5 * p->def.w_alpha * var;
}

/* E_bnd (eq. 3.11). */
static double boundary_term(const cs_planarize *p, double *gbar)
{
    double w = p->def.w_bnd / (p->l0 * p->l0), e = 0;
    for (int64_t k = 0; k < p->nb; ++k) {
        int64_t j = p->bnodes[k];
        double d[3];
        v3_sub(p->cbar + 3 * j, p->btarget + 3 * k, d);
        e += 0.5 * w * v3_dot(d, d);
        if (gbar)
            for (int i = 0; i < 3; ++i) gbar[3 * j + i] += w * d[i];
    }
    return e;
}

void csi_plan_geometry_terms(const cs_planarize *p, const double *x, cs_planarize_terms *t, double *gflat,
                             double *gbar, double *guv)
{
    t->len = length_term(p, x, gflat, gbar);
    t->alpha = angle_term(p, x, gflat, gbar, guv);
    t->bnd = boundary_term(p, gbar);
}

/* Twice the signed area of the flat triangle (a, b, c) and, when g is not NULL, its gradient
 * (6 entries: a, b, c). */
static double area2(const double *x, int64_t a, int64_t b, int64_t c, double *g)
{
    double ux = x[2 * b] - x[2 * a], uy = x[2 * b + 1] - x[2 * a + 1];
    double vx = x[2 * c] - x[2 * a], vy = x[2 * c + 1] - x[2 * a + 1];
    if (g) {
        g[2] = vy, g[3] = -vx, g[4] = -uy, g[5] = ux;
        g[0] = -g[2] - g[4], g[1] = -g[3] - g[5];
    }
    return ux * vy - uy * vx;
}

void cs_planarize_constraints(const cs_planarize *p, const double *x, double *c, double *jac)
{
    CS_ASSERT(p && x && c);
    int64_t n = 4 * p->nj;
    double eps = p->def.area_eps * p->area, s = 1 / p->aref;
    /* the two triangulations (A.1): (4, 1, 2) + (2, 3, 4) and (1, 2, 3) + (3, 4, 1), corners 0-based */
    static const int tri[4][3] = {{3, 0, 1}, {1, 2, 3}, {0, 1, 2}, {2, 3, 0}};
    for (int64_t q = 0; q < p->nq; ++q) {
        const int64_t *o = p->quads + 4 * q;
        double A[4];
        for (int k = 0; k < 4; ++k) A[k] = 0.5 * area2(x, o[tri[k][0]], o[tri[k][1]], o[tri[k][2]], NULL);
        int m0 = A[0] <= A[1] ? 0 : 1, m1 = A[2] <= A[3] ? 2 : 3, best = A[m0] >= A[m1] ? m0 : m1;
        c[q] = (A[best] - eps) * s;
        if (!jac) continue;
        double *row = jac + q * n, g[6];
        memset(row, 0, sizeof(double) * (size_t)n);
        area2(x, o[tri[best][0]], o[tri[best][1]], o[tri[best][2]], g);
        for (int k = 0; k < 3; ++k)
            for (int i = 0; i < 2; ++i) row[2 * o[tri[best][k]] + i] += 0.5 * s * g[2 * k + i];
    }
}

void cs_planarize_deployed(const cs_planarize *p, const double *x, double *xyz)
{
    CS_ASSERT(p && x && xyz);
    const double *uv = x + 2 * p->nj;
    for (int64_t j = 0; j < p->nj; ++j) cs_surface_position(p->surface, uv[2 * j], uv[2 * j + 1], xyz + 3 * j);
}
