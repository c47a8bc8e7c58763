/* Checks shared by the kit's test suites (kit_check.h). */
#include "kit_check.h"

#include "test_util.h"

double cs_test_kit_rest_vjp_error(const cs_kit_rational *r, uint64_t seed)
{
    int64_t nv = cs_kit_rational_nvars(r), np = cs_linkage_nparams(cs_kit_rational_linkage((cs_kit_rational *)r));
    double *w = cs_malloc(sizeof(double) * (size_t)(3 * np + 4 * nv));
    assert_non_null(w);
    double *pp = w + np, *pm = pp + np, *g = pm + np, *dq = g + nv, *qp = dq + nv, *qm = qp + nv;
    cs_test_rng rng = {seed};
    for (int64_t i = 0; i < np; ++i) w[i] = cs_test_uniform(&rng, -1, 1);
    for (int64_t i = 0; i < nv; ++i) dq[i] = cs_test_uniform(&rng, -1, 1);
    const double *q0 = cs_kit_rational_q0(r);
    cs_kit_rational_rest_vjp(r, q0, w, g);
    double h = 1e-6, an = 0, fd = 0;
    for (int64_t i = 0; i < nv; ++i) qp[i] = q0[i] + h * dq[i], qm[i] = q0[i] - h * dq[i], an += g[i] * dq[i];
    cs_error err;
    assert_int_equal(cs_kit_rational_rest_params(r, qp, pp, &err), CS_OK);
    assert_int_equal(cs_kit_rational_rest_params(r, qm, pm, &err), CS_OK);
    for (int64_t i = 0; i < np; ++i) fd += w[i] * (pp[i] - pm[i]) / (2 * h);
    cs_free(w);
    return fabs(an - fd) / fabs(fd);
}
