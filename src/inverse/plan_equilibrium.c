/* The equilibrium term E_eq of the planarization (thesis eq. 3.10, Appendix A.5) and the mean
 * opening angle ᾱ of the straight-segment linkage (cshell/planarize.h, design note).
 *
 * Each curve is one discrete elastic rod whose vertices are the curve's joints (src/rod): its rest
 * lengths and rest curvatures come from the flat joints c (a planar rest state, d2 = +z: κ̄_i =
 * (2 tan(φ_i/2), 0) with φ_i the signed turning angle, rest twist 0), its vertices are the
 * deployed joints c̄, and its material angles θ* minimize its energy with c̄ held (Newton on θ
 * alone; the reference frames depend on c̄ only). The residual force is
 *   r = ∂E/∂c̄ (c̄, θ*, p) − λ* ∂ᾱ/∂c̄,   λ* = (∂E/∂c̄ · ∂ᾱ/∂c̄) / ‖∂ᾱ/∂c̄‖²
 * and E_eq = k/2 ‖r‖², k = w_eq / (Y A0)². λ* is the minimizer of ‖r‖ (r ⊥ ∂ᾱ/∂c̄), so its
 * derivative drops out of the gradient; θ* enters through the adjoint y of each rod,
 * (∂²E/∂θ²) y = −(∂²E/∂θ∂c̄) r, and
 *   dE_eq/dc̄ = k [(∂²E/∂c̄²) r + (∂²E/∂c̄∂θ) y − λ* (∂²ᾱ/∂c̄²) r]
 *   dE_eq/dp = k [rᵀ ∂²E/∂c̄∂p + yᵀ ∂²E/∂θ∂p]   (the rod's mixed product with w = (r, y))
 * then through p(c) (rest lengths and curvatures of the flat polylines) to c. The product
 * (∂²ᾱ/∂c̄²) r comes from forward-mode dual numbers through the angle's gradient. */
#include <math.h>
#include <string.h>

#include "geom/vec3.h"
#include "inverse/planarize_internal.h"

extern void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
extern void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a, const int *lda, double *b,
                    const int *ldb, int *info);
extern void dsyev_(const char *jobz, const char *uplo, const int *n, double *a, const int *lda, double *w, double *work,
                   const int *lwork, int *info);

/* ---------------------------------------------------------------------------------- */
/* The opening angles, with dual numbers for the Hessian-vector product */

typedef struct dual {
    double v, d; /* value and directional derivative */
} dual;

static dual d_add(dual a, dual b) { return (dual){a.v + b.v, a.d + b.d}; }
static dual d_sub(dual a, dual b) { return (dual){a.v - b.v, a.d - b.d}; }
static dual d_mul(dual a, dual b) { return (dual){a.v * b.v, a.d * b.v + a.v * b.d}; }
static dual d_div(dual a, dual b) { return (dual){a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)}; }
static dual d_sqrt(dual a)
{
    double s = sqrt(a.v);
    return (dual){s, a.d / (2 * s)};
}
static void d_cross(const dual a[3], const dual b[3], dual o[3])
{
    o[0] = d_sub(d_mul(a[1], b[2]), d_mul(a[2], b[1]));
    o[1] = d_sub(d_mul(a[2], b[0]), d_mul(a[0], b[2]));
    o[2] = d_sub(d_mul(a[0], b[1]), d_mul(a[1], b[0]));
}
static dual d_dot(const dual a[3], const dual b[3]) { return d_add(d_add(d_mul(a[0], b[0]), d_mul(a[1], b[1])), d_mul(a[2], b[2])); }

/* The gradient of α(a, b) = atan2(|a × b|, a · b), the angle between a and b, in direction
 * (δa, δb): with s = |a × b|, ŵ = (a × b)/s, c = a · b, D = s² + c²,
 *   ∂α/∂a = (c (b × ŵ) − s b)/D,   ∂α/∂b = (c (ŵ × a) − s a)/D
 * as dual numbers (values: the gradient; derivatives: the Hessian times (δa, δb)). */
static void angle_gradient(const double a0[3], const double b0[3], const double da[3], const double db[3], dual ga[3],
                           dual gb[3])
{
    dual a[3], b[3], w[3], wh[3], bw[3], wa[3];
    for (int i = 0; i < 3; ++i) a[i] = (dual){a0[i], da[i]}, b[i] = (dual){b0[i], db[i]};
    d_cross(a, b, w);
    dual s = d_sqrt(d_dot(w, w)), c = d_dot(a, b), D = d_add(d_mul(s, s), d_mul(c, c));
    for (int i = 0; i < 3; ++i) wh[i] = d_div(w[i], s);
    d_cross(b, wh, bw);
    d_cross(wh, a, wa);
    for (int i = 0; i < 3; ++i) {
        ga[i] = d_div(d_sub(d_mul(c, bw[i]), d_mul(s, b[i])), D);
        gb[i] = d_div(d_sub(d_mul(c, wa[i]), d_mul(s, a[i])), D);
    }
}

double csi_plan_mean_angle(const cs_planarize *p)
{
    double sum = 0;
    for (int64_t k = 0; k < p->na; ++k) {
        const int64_t *o = p->angles + 5 * k;
        double a[3], b[3], w[3];
        v3_sub(p->cbar + 3 * o[2], p->cbar + 3 * o[1], a);
        v3_sub(p->cbar + 3 * o[4], p->cbar + 3 * o[3], b);
        v3_cross(a, b, w);
        sum += atan2(v3_norm(w), v3_dot(a, b));
    }
    return p->na ? sum / (double)p->na : 0;
}

/* ∂ᾱ/∂c̄ into g and, when v is not NULL, (∂²ᾱ/∂c̄²) v into hv (3 nj each, overwritten). */
static void mean_angle_derivatives(const cs_planarize *p, const double *v, double *g, double *hv)
{
    memset(g, 0, sizeof(double) * 3 * (size_t)p->nj);
    if (hv) memset(hv, 0, sizeof(double) * 3 * (size_t)p->nj);
    double f = p->na ? 1.0 / (double)p->na : 0;
    for (int64_t k = 0; k < p->na; ++k) {
        const int64_t *o = p->angles + 5 * k;
        double a[3], b[3], da[3] = {0, 0, 0}, db[3] = {0, 0, 0};
        v3_sub(p->cbar + 3 * o[2], p->cbar + 3 * o[1], a);
        v3_sub(p->cbar + 3 * o[4], p->cbar + 3 * o[3], b);
        if (v) v3_sub(v + 3 * o[2], v + 3 * o[1], da), v3_sub(v + 3 * o[4], v + 3 * o[3], db);
        dual ga[3], gb[3];
        angle_gradient(a, b, da, db, ga, gb);
        for (int i = 0; i < 3; ++i) {
            g[3 * o[2] + i] += f * ga[i].v, g[3 * o[1] + i] -= f * ga[i].v;
            g[3 * o[4] + i] += f * gb[i].v, g[3 * o[3] + i] -= f * gb[i].v;
            if (!hv) continue;
            hv[3 * o[2] + i] += f * ga[i].d, hv[3 * o[1] + i] -= f * ga[i].d;
            hv[3 * o[4] + i] += f * gb[i].d, hv[3 * o[3] + i] -= f * gb[i].d;
        }
    }
}

/* ---------------------------------------------------------------------------------- */
/* One rod */

/* The rest curvature 2 (e0 × e1)/(|e0||e1| + e0 · e1) of a planar polyline (2 tan(φ/2), φ the
 * signed turning angle) and, with g0, g1 not NULL, its gradients in e0 and e1. False when the
 * polyline folds back (or an edge has zero length). */
static bool flat_curvature(const double e0[2], const double e1[2], double *kappa, double g0[2], double g1[2])
{
    double l0 = hypot(e0[0], e0[1]), l1 = hypot(e1[0], e1[1]);
    double X = e0[0] * e1[1] - e0[1] * e1[0], D = l0 * l1 + e0[0] * e1[0] + e0[1] * e1[1];
    if (!(l0 > 0) || !(l1 > 0) || !(D > 1e-12 * l0 * l1)) return false;
    *kappa = 2 * X / D;
    if (g0) {
        double dX0[2] = {e1[1], -e1[0]}, dX1[2] = {-e0[1], e0[0]};
        for (int i = 0; i < 2; ++i) {
            double dD0 = l1 / l0 * e0[i] + e1[i], dD1 = l0 / l1 * e1[i] + e0[i];
            g0[i] = 2 * (dX0[i] * D - X * dD0) / (D * D);
            g1[i] = 2 * (dX1[i] * D - X * dD1) / (D * D);
        }
    }
    return true;
}

/* The rod of curve c with its rest quantities from the flat joints and its vertices on the
 * deployed joints with θ = theta (NULL: 0): p->rod_x. False when either cannot be set. */
static bool rod_setup(cs_planarize *p, int64_t c, const double *x, const double *theta)
{
    cs_rod *rod = p->rods[c];
    const int64_t *n = p->cnodes + p->cstart[c], nv = p->cstart[c + 1] - p->cstart[c], ne = nv - 1;
    double *q = p->rod_p;
    for (int64_t e = 0; e < ne; ++e) {
        q[e] = hypot(x[2 * n[e + 1]] - x[2 * n[e]], x[2 * n[e + 1] + 1] - x[2 * n[e] + 1]);
        q[ne + 2 * (nv - 2) + (nv - 2) + e] = 1; /* section scale */
    }
    for (int64_t i = 1; i + 1 < nv; ++i) {
        double e0[2] = {x[2 * n[i]] - x[2 * n[i - 1]], x[2 * n[i] + 1] - x[2 * n[i - 1] + 1]};
        double e1[2] = {x[2 * n[i + 1]] - x[2 * n[i]], x[2 * n[i + 1] + 1] - x[2 * n[i] + 1]};
        if (!flat_curvature(e0, e1, &q[ne + 2 * (i - 1)], NULL, NULL)) return false;
        q[ne + 2 * (i - 1) + 1] = 0;
        q[ne + 2 * (nv - 2) + (i - 1)] = 0; /* rest twist */
    }
    cs_error scratch;
    if (cs_rod_params_set(rod, q, &scratch) != CS_OK) return false;
    double *xr = p->rod_x;
    for (int64_t i = 0; i < nv; ++i) v3_copy(p->cbar + 3 * n[i], xr + 3 * i);
    for (int64_t e = 0; e < ne; ++e) xr[3 * nv + e] = theta ? theta[e] : 0;
    return cs_rod_set_state(rod, xr, &scratch) == CS_OK;
}

/* The rod's dense Hessian at p->rod_x into p->rod_H (n × n). */
static void rod_dense_hessian(cs_planarize *p, int64_t c, int64_t n)
{
    cs_sparse *h = p->hess[c];
    cs_sparse_zero(h);
    cs_rod_hessian_add(p->rods[c], p->rod_x, NULL, h);
    double *H = p->rod_H;
    memset(H, 0, sizeof(double) * (size_t)(n * n));
    for (int64_t j = 0; j < n; ++j)
        for (int64_t k = h->colptr[j]; k < h->colptr[j + 1]; ++k) {
            int64_t i = h->rowind[k];
            H[i * n + j] = H[j * n + i] = h->values[k];
        }
}

/* Cholesky factor (lower, in F: ne × ne) of the θθ block of p->rod_H plus shift·I. */
static bool theta_factor(const cs_planarize *p, int64_t n, int64_t nv, int64_t ne, double shift, double *F)
{
    for (int64_t a = 0; a < ne; ++a)
        for (int64_t b = 0; b < ne; ++b) F[a * ne + b] = p->rod_H[(3 * nv + a) * n + 3 * nv + b] + (a == b ? shift : 0);
    int m = (int)ne, info = 0;
    dpotrf_("L", &m, F, &m, &info);
    return info == 0;
}

/* The torsional stiffness scale GJ / mean rest length of curve c's rod (N m per rad), after
 * rod_setup: the tolerances and shifts of θ* are relative to it. */
static double theta_scale(const cs_planarize *p, int64_t c)
{
    int64_t ne = p->cstart[c + 1] - p->cstart[c] - 1;
    double l = 0;
    for (int64_t e = 0; e < ne; ++e) l += p->rod_p[e] / (double)ne;
    return p->def.props.GJ / l;
}

/* The factor of the θθ block at θ*: unshifted, or with a shift of up to 1e-6 of the torsional
 * scale where the block is singular or slightly indefinite to within it. That happens on a
 * straight rod on a straight rest (a uniform rotation of its material frames costs nothing: the
 * adjoint's right-hand side has no component along it) and on nearly straight ones (a rotation
 * costs only the bending of the small curvature: θ* is a minimum only to that tolerance). */
static bool theta_factor_at_minimum(const cs_planarize *p, int64_t c, int64_t n, int64_t nv, double *F)
{
    double ks = theta_scale(p, c);
    bool pd = theta_factor(p, n, nv, nv - 1, 0, F);
    for (double shift = 1e-10 * ks; !pd && shift <= 1e-6 * ks; shift *= 100) pd = theta_factor(p, n, nv, nv - 1, shift, F);
    return pd;
}

/* A step where the θθ block H = Q Λ Qᵀ is not positive definite (near a saddle of the energy in
 * θ, e.g. a material frame turned the wrong way round a nearly straight rod): the saddle-free
 * Newton step −Q |Λ|⁻¹ Qᵀ g (eigenvalues floored at 1e-8 of the torsional scale), which goes
 * downhill along the directions of negative curvature, plus 0.3 rad along the most negative one
 * (downhill, or either way when g has no component along it) so that an exact saddle is left.
 * Eigenvectors in F, the eigenvalues and LAPACK's workspace in the rod scratch. */
static bool saddle_free_step(cs_planarize *p, int64_t n, int64_t nv, int64_t ne, double ks, const double *g, double *F,
                             double *dth)
{
    for (int64_t a = 0; a < ne; ++a)
        for (int64_t b = 0; b < ne; ++b) F[a * ne + b] = p->rod_H[(3 * nv + a) * n + 3 * nv + b];
    double *lam = p->rod_w, *work = p->rod_gp;
    int m = (int)ne, lwork = (int)(3 * ne), info = 0;
    dsyev_("V", "L", &m, F, &m, lam, work, &lwork, &info);
    if (info != 0) return false;
    memset(dth, 0, sizeof(double) * (size_t)ne);
    for (int64_t k = 0; k < ne; ++k) {
        const double *q = F + k * ne;
        double qg = 0;
        for (int64_t e = 0; e < ne; ++e) qg += q[e] * g[e];
        double s = -qg / fmax(fabs(lam[k]), 1e-8 * ks);
        if (k == 0 && lam[0] < -1e-8 * ks) s += qg > 0 ? -0.3 : 0.3;
        for (int64_t e = 0; e < ne; ++e) dth[e] += s * q[e];
    }
    return true;
}

/* θ* of curve c by Newton on θ from d2 along the surface normal (Armijo backtracking, a shift of
 * the θθ block where it is not positive definite), into the rod's state p->rod_x, polished by one
 * more Newton step once converged (so that θ* is the minimum to rounding, whatever the start);
 * false when it does not converge to a minimum in 50 iterations. */
static bool rod_theta_star(cs_planarize *p, int64_t c, double *F)
{
    cs_rod *rod = p->rods[c];
    const int64_t *nd = p->cnodes + p->cstart[c], nv = p->cstart[c + 1] - p->cstart[c], ne = nv - 1;
    int64_t n = cs_rod_nvars(rod);
    double *xr = p->rod_x, *g = p->rod_g, *dth = p->rod_tmp;
    for (int64_t e = 0; e < ne; ++e) { /* d2 = −sin θ a + cos θ b along the normal */
        double t[3], d1[3], d2[3], nrm[3];
        cs_rod_material_frame(rod, xr, e, t, d1, d2);
        v3_add(p->pts[nd[e]].n, p->pts[nd[e + 1]].n, nrm);
        xr[3 * nv + e] = atan2(-v3_dot(nrm, d1), v3_dot(nrm, d2));
    }
    if (ne < 2) return true; /* one edge: no bending or twisting, θ has no effect */
    double ks = theta_scale(p, c), tol = 1e-12 * ks;
    int m = (int)ne, one = 1, info = 0;
    for (int it = 0; it < 50; ++it) {
        memset(g, 0, sizeof(double) * (size_t)n);
        cs_rod_gradient_add(rod, xr, g);
        rod_dense_hessian(p, c, n);
        double gmax = 0;
        for (int64_t e = 0; e < ne; ++e) gmax = fmax(gmax, fabs(g[3 * nv + e]));
        if (!isfinite(gmax)) return false;
        if (gmax <= tol) {
            if (!theta_factor_at_minimum(p, c, n, nv, F)) return false;
            for (int64_t e = 0; e < ne; ++e) dth[e] = -g[3 * nv + e];
            dpotrs_("L", &m, &one, F, &m, dth, &m, &info);
            for (int64_t e = 0; e < ne; ++e) xr[3 * nv + e] += dth[e];
            return true;
        }
        if (theta_factor(p, n, nv, ne, 0, F)) {
            for (int64_t e = 0; e < ne; ++e) dth[e] = -g[3 * nv + e];
            dpotrs_("L", &m, &one, F, &m, dth, &m, &info);
            double smax = 0, tmax = 0;
            for (int64_t e = 0; e < ne; ++e) smax = fmax(smax, fabs(dth[e])), tmax = fmax(tmax, fabs(xr[3 * nv + e]));
            if (smax <= 1e-13 * (1 + tmax)) { /* converged to rounding: the last step is the polish */
                for (int64_t e = 0; e < ne; ++e) xr[3 * nv + e] += dth[e];
                return true;
            }
        } else if (!saddle_free_step(p, n, nv, ne, ks, g + 3 * nv, F, dth)) {
            return false;
        }
        double E0 = cs_rod_energy(rod, xr, NULL), slope = 0, step = 1;
        for (int64_t e = 0; e < ne; ++e) slope += g[3 * nv + e] * dth[e];
        for (int k = 0; k < 40; ++k, step *= 0.5) {
            for (int64_t e = 0; e < ne; ++e) xr[3 * nv + e] += step * dth[e];
            double E1 = cs_rod_energy(rod, xr, NULL);
            if (E1 <= E0 + 1e-4 * step * slope || fabs(E1 - E0) <= 1e-15 * fabs(E0)) break;
            for (int64_t e = 0; e < ne; ++e) xr[3 * nv + e] -= step * dth[e];
        }
    }
    return false;
}

/* The chain through the flat rest quantities: gflat += (∂p/∂c)ᵀ gp for curve c at x. */
static void rest_chain(const cs_planarize *p, int64_t c, const double *x, const double *gp, double *gflat)
{
    const int64_t *n = p->cnodes + p->cstart[c], nv = p->cstart[c + 1] - p->cstart[c], ne = nv - 1;
    for (int64_t e = 0; e < ne; ++e) {
        double d[2] = {x[2 * n[e + 1]] - x[2 * n[e]], x[2 * n[e + 1] + 1] - x[2 * n[e] + 1]}, l = hypot(d[0], d[1]);
        for (int i = 0; i < 2; ++i) gflat[2 * n[e + 1] + i] += gp[e] * d[i] / l, gflat[2 * n[e] + i] -= gp[e] * d[i] / l;
    }
    for (int64_t i = 1; i + 1 < nv; ++i) {
        double e0[2] = {x[2 * n[i]] - x[2 * n[i - 1]], x[2 * n[i] + 1] - x[2 * n[i - 1] + 1]};
        double e1[2] = {x[2 * n[i + 1]] - x[2 * n[i]], x[2 * n[i + 1] + 1] - x[2 * n[i] + 1]};
        double k, g0[2], g1[2], w = gp[ne + 2 * (i - 1)];
        flat_curvature(e0, e1, &k, g0, g1);
        for (int j = 0; j < 2; ++j) {
            gflat[2 * n[i - 1] + j] -= w * g0[j];
            gflat[2 * n[i] + j] += w * (g0[j] - g1[j]);
            gflat[2 * n[i + 1] + j] += w * g1[j];
        }
    }
}

cs_status csi_plan_equilibrium(cs_planarize *p, const double *x, double *energy, double *lambda, double *gflat,
                               double *gbar, cs_error *err)
{
    int64_t nj = p->nj;
    double *r = p->r;
    memset(r, 0, sizeof(double) * 3 * (size_t)nj);
    for (int64_t c = 0; c < p->nc; ++c) {
        const int64_t *nd = p->cnodes + p->cstart[c], nv = p->cstart[c + 1] - p->cstart[c];
        if (!rod_setup(p, c, x, NULL))
            return cs_error_set(err, CS_NOT_CONVERGED, "planarize: curve %lld: the flat or deployed polyline is degenerate",
                                (long long)c);
        if (!rod_theta_star(p, c, p->rod_F))
            return cs_error_set(err, CS_NOT_CONVERGED, "planarize: curve %lld: no material angles minimize its energy", (long long)c);
        memcpy(p->rod_theta + p->theta_start[c], p->rod_x + 3 * nv, sizeof(double) * (size_t)(nv - 1));
        double *g = p->rod_g;
        memset(g, 0, sizeof(double) * (size_t)cs_rod_nvars(p->rods[c]));
        cs_rod_gradient_add(p->rods[c], p->rod_x, g);
        for (int64_t i = 0; i < nv; ++i)
            for (int k = 0; k < 3; ++k) r[3 * nd[i] + k] += g[3 * i + k];
    }
    mean_angle_derivatives(p, NULL, p->galpha, NULL);
    double ra = 0, aa = 0;
    for (int64_t k = 0; k < 3 * nj; ++k) ra += r[k] * p->galpha[k], aa += p->galpha[k] * p->galpha[k];
    double lam = aa > 0 ? ra / aa : 0, rr = 0;
    for (int64_t k = 0; k < 3 * nj; ++k) r[k] -= lam * p->galpha[k], rr += r[k] * r[k];
    double kf = p->def.w_eq / (p->def.props.EA * p->def.props.EA);
    *energy = 0.5 * kf * rr;
    *lambda = lam;
    if (!isfinite(*energy)) return cs_error_set(err, CS_NOT_CONVERGED, "planarize: the residual forces are not finite");
    if (!gflat) return CS_OK;
    for (int64_t c = 0; c < p->nc; ++c) {
        cs_rod *rod = p->rods[c];
        const int64_t *nd = p->cnodes + p->cstart[c], nv = p->cstart[c + 1] - p->cstart[c], ne = nv - 1;
        int64_t n = cs_rod_nvars(rod), np = cs_rod_nparams(rod);
        if (!rod_setup(p, c, x, p->rod_theta + p->theta_start[c]))
            return cs_error_set(err, CS_NOT_CONVERGED, "planarize: curve %lld: the polyline is degenerate", (long long)c);
        rod_dense_hessian(p, c, n);
        double *w = p->rod_w, *H = p->rod_H;
        for (int64_t i = 0; i < nv; ++i) v3_copy(r + 3 * nd[i], w + 3 * i);
        for (int64_t e = 0; e < ne; ++e) { /* y = −(∂²E/∂θ²)⁻¹ (∂²E/∂θ∂c̄) r */
            double s = 0;
            for (int64_t i = 0; i < 3 * nv; ++i) s += H[(3 * nv + e) * n + i] * w[i];
            w[3 * nv + e] = -s;
        }
        if (ne >= 2) {
            if (!theta_factor_at_minimum(p, c, n, nv, p->rod_F))
                return cs_error_set(err, CS_NOT_CONVERGED, "planarize: curve %lld: θ* is not a minimum", (long long)c);
            int m = (int)ne, one = 1, info = 0;
            dpotrs_("L", &m, &one, p->rod_F, &m, w + 3 * nv, &m, &info);
        } else {
            w[3 * nv] = 0;
        }
        for (int64_t i = 0; i < 3 * nv; ++i) { /* (∂²E/∂c̄²) r + (∂²E/∂c̄∂θ) y */
            double s = 0;
            for (int64_t k = 0; k < n; ++k) s += H[i * n + k] * w[k];
            gbar[3 * nd[i / 3] + i % 3] += kf * s;
        }
        double *gp = p->rod_gp;
        memset(gp, 0, sizeof(double) * (size_t)np);
        cs_rod_mixed_vjp(rod, p->rod_x, w, gp);
        for (int64_t k = 0; k < np; ++k) gp[k] *= kf;
        rest_chain(p, c, x, gp, gflat);
    }
    mean_angle_derivatives(p, r, p->galpha, p->hr);
    for (int64_t k = 0; k < 3 * nj; ++k) gbar[k] -= kf * lam * p->hr[k];
    return CS_OK;
}
