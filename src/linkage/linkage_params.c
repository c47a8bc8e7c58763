/* Rest parameters of a linkage and their derivatives (see include/cshell/linkage.h).
 *
 * With x(q) the rod states of the segments, E(q, p) = Σ_s E_s(x_s(q), p_s): ∂E/∂p is the segments'
 * own ∂E_s/∂p_s, and ∂²E/∂q∂p = Σ_s (∂x_s/∂q)ᵀ ∂²E_s/∂x∂p, since the joint map does not depend on p
 * (its second derivative multiplies ∂E/∂x, not p). The JVP pulls the rods' mixed JVPs back through
 * the joint maps, the VJP pushes w forward through them; both map the average-angle variables
 * through the same sparse matrix as the gradient (Appendix A.1). */
#include <string.h>

#include "linkage/linkage_internal.h"

int64_t cs_linkage_nparams(const cs_linkage *lk)
{
    int64_t n = 0;
    for (int64_t s = 0; s < lk->ns; ++s) n += cs_rod_nparams(lk->segs[s].rod);
    return n;
}

int64_t cs_linkage_param_offset(const cs_linkage *lk, int64_t seg)
{
    CS_ASSERT(lk && seg >= 0 && seg < lk->ns);
    int64_t n = 0;
    for (int64_t s = 0; s < seg; ++s) n += cs_rod_nparams(lk->segs[s].rod);
    return n;
}

void cs_linkage_params_get(const cs_linkage *lk, double *p)
{
    for (int64_t s = 0; s < lk->ns; ++s) {
        cs_rod_params_get(lk->segs[s].rod, p);
        p += cs_rod_nparams(lk->segs[s].rod);
    }
}

/* Segment parameters are valid when a clone of the rod accepts them (the rod's own checks). */
static cs_status check_segment_params(const cs_rod *rod, const double *p, int64_t s, cs_error *err)
{
    cs_error e2;
    cs_rod *c = cs_rod_clone(rod, &e2);
    if (!c) return cs_error_set(err, e2.status, "segment %lld: %s", (long long)s, e2.message);
    cs_status st = cs_rod_params_set(c, p, &e2);
    cs_rod_destroy(&c);
    if (st != CS_OK) return cs_error_set(err, st, "segment %lld: %s", (long long)s, e2.message);
    return CS_OK;
}

cs_status cs_linkage_params_set(cs_linkage *lk, const double *p, cs_error *err)
{
    if (!lk || !p) return cs_error_set(err, CS_ERR_INVALID, "linkage params: NULL argument");
    const double *ps = p;
    for (int64_t s = 0; s < lk->ns; ++s) {
        cs_status st = check_segment_params(lk->segs[s].rod, ps, s, err);
        if (st != CS_OK) return st;
        ps += cs_rod_nparams(lk->segs[s].rod);
    }
    for (int64_t s = 0; s < lk->ns; ++s) {
        cs_rod_params_set(lk->segs[s].rod, p, NULL);
        p += cs_rod_nparams(lk->segs[s].rod);
    }
    lk->finite_known = false;
    return CS_OK;
}

cs_status cs_linkage_param_gradient(cs_linkage *lk, const double *q, double *gp, cs_error *err)
{
    if (!lk || !q || !gp) return cs_error_set(err, CS_ERR_INVALID, "linkage param gradient: NULL argument");
    csi_lk_to_plain(lk, q, lk->qp);
    memset(gp, 0, sizeof(double) * (size_t)cs_linkage_nparams(lk));
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        if (!csi_lk_place(lk, lk->qp, s, sg->x) || !cs_rod_param_gradient_add(sg->rod, sg->x, gp))
            return cs_error_set(err, CS_ERR_NUMERIC, "segment %lld: degenerate geometry", (long long)s);
        gp += cs_rod_nparams(sg->rod);
    }
    return CS_OK;
}

cs_status csi_lk_place_all(cs_linkage *lk, const double *q, cs_error *err)
{
    cs_status st = csi_lk_check_accepted(lk, q, err);
    if (st != CS_OK) return st;
    csi_lk_to_plain(lk, q, lk->qp);
    for (int64_t s = 0; s < lk->ns; ++s)
        if (!csi_lk_place(lk, lk->qp, s, lk->segs[s].x))
            return cs_error_set(err, CS_ERR_NUMERIC, "segment %lld: degenerate joint edge", (long long)s);
    return CS_OK;
}

cs_status cs_linkage_mixed_jvp(cs_linkage *lk, const double *q, const double *dp, double *out_q, cs_error *err)
{
    if (!lk || !q || !dp || !out_q) return cs_error_set(err, CS_ERR_INVALID, "linkage mixed JVP: NULL argument");
    cs_status st = csi_lk_place_all(lk, q, err);
    if (st == CS_OK) csi_lk_mixed_jvp_placed(lk, dp, out_q);
    return st;
}

void csi_lk_mixed_jvp_placed(cs_linkage *lk, const double *dp, double *out_q)
{
    memset(lk->gp, 0, sizeof(double) * (size_t)lk->nvars);
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        int64_t np = cs_rod_nparams(sg->rod), k = 0;
        while (k < np && dp[k] == 0) ++k;
        if (k < np) { /* a segment whose parameters stay adds exactly zero */
            memset(sg->g, 0, sizeof(double) * (size_t)sg->nx);
            cs_rod_mixed_jvp(sg->rod, sg->x, dp, sg->g);
            csi_lk_pull_back(lk, sg, NULL, sg->g, lk->gp);
        }
        dp += np;
    }
    csi_lk_gradient_from_plain(lk, lk->gp, out_q);
}

cs_status cs_linkage_mixed_vjp(cs_linkage *lk, const double *q, const double *w, double *out_p, cs_error *err)
{
    if (!lk || !q || !w || !out_p) return cs_error_set(err, CS_ERR_INVALID, "linkage mixed VJP: NULL argument");
    cs_status st = csi_lk_place_all(lk, q, err);
    if (st != CS_OK) return st;
    /* The plain-variable direction of w: α_k = Σ c w (the change of variables is linear). */
    csi_lk_to_plain(lk, w, lk->gp);
    memset(out_p, 0, sizeof(double) * (size_t)cs_linkage_nparams(lk));
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        csi_lk_push_forward(lk, sg, lk->gp, sg->g);
        cs_rod_mixed_vjp(sg->rod, sg->x, sg->g, out_p);
        out_p += cs_rod_nparams(sg->rod);
    }
    return CS_OK;
}

cs_status cs_linkage_param_hvp(cs_linkage *lk, const double *q, const double *dp, double *out, cs_error *err)
{
    if (!lk || !q || !dp || !out) return cs_error_set(err, CS_ERR_INVALID, "linkage param HVP: NULL argument");
    csi_lk_to_plain(lk, q, lk->qp);
    memset(out, 0, sizeof(double) * (size_t)cs_linkage_nparams(lk));
    for (int64_t s = 0; s < lk->ns; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        if (!csi_lk_place(lk, lk->qp, s, sg->x) || !cs_rod_param_hvp(sg->rod, sg->x, dp, out))
            return cs_error_set(err, CS_ERR_NUMERIC, "segment %lld: degenerate geometry", (long long)s);
        dp += cs_rod_nparams(sg->rod), out += cs_rod_nparams(sg->rod);
    }
    return CS_OK;
}

