/* A smoothed maximum of the von Mises stress of a linkage state (include/cshell/design_terms.h):
 * the p-norm of the per-vertex values of cs_linkage_von_mises (include/cshell/stress.h), scaled
 * by their maximum so that no power overflows, and its gradient
 *   ∂S/∂σ_v = (σ_v / S)^(p−1)   (each in [0, 1]: σ_v ≤ σ_max ≤ S),
 * handed to the stress's vector-Jacobian product as the vertex weights. */
#include <math.h>

#include "cshell/design_terms.h"

cs_status cs_linkage_von_mises_pnorm(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                                     double exponent, double *value, double *max, double *gq, double *gp,
                                     cs_error *err)
{
    if (!lk || !value) return cs_error_set(err, CS_ERR_INVALID, "von Mises p-norm: NULL argument");
    if (!(exponent >= 1) || !isfinite(exponent))
        return cs_error_set(err, CS_ERR_INVALID, "von Mises p-norm: exponent %g must be finite and >= 1", exponent);
    int64_t n = cs_linkage_von_mises_count(lk);
    double *sv = cs_malloc(sizeof(double) * (size_t)(n > 0 ? n : 1)), m = 0;
    if (!sv) return cs_error_set(err, CS_ERR_NOMEM, "von Mises p-norm: out of memory");
    cs_status st = cs_linkage_von_mises(lk, q, materials, sv, &m, err);
    if (st == CS_OK) {
        double sum = 0;
        for (int64_t i = 0; i < n && m > 0; ++i) sum += pow(sv[i] / m, exponent);
        *value = m > 0 ? m * pow(sum, 1.0 / exponent) : 0;
        if (max) *max = m;
    }
    if (st == CS_OK && (gq || gp)) {
        /* a zero stress has weight 0 for p > 1 (the p-norm is differentiable there; stress.h) */
        for (int64_t i = 0; i < n; ++i) sv[i] = *value > 0 && sv[i] > 0 ? pow(sv[i] / *value, exponent - 1) : 0;
        st = cs_linkage_von_mises_vjp(lk, q, materials, sv, gq, gp, err);
    }
    cs_free(sv);
    return st;
}
