/* The parts' reuse across the designs of a kit (cshell/kit.h "Reuse", thesis Fig. 5.15). */
#include <string.h>

#include "cshell/kit.h"

/* Jaccard index of the designs in the subset mask (bit i: design i) over the part sets use (np
 * entries per design): the parts every one of them uses over those any of them uses (1 when none). */
static double jaccard(const bool *use, int64_t np, int ndesigns, uint32_t mask)
{
    int64_t all = 0, any = 0;
    for (int64_t p = 0; p < np; ++p) {
        bool a = true, o = false;
        for (int i = 0; i < ndesigns; ++i)
            if (mask >> i & 1u) a = a && use[(size_t)i * (size_t)np + (size_t)p], o = o || use[(size_t)i * (size_t)np + (size_t)p];
        all += a, any += o;
    }
    return any > 0 ? (double)all / (double)any : 1.0;
}

/* The index of the pair (i, j) (any number of designs). */
static double jaccard2(const bool *use, int64_t np, int i, int j)
{
    int64_t all = 0, any = 0;
    for (int64_t p = 0; p < np; ++p) {
        bool a = use[(size_t)i * (size_t)np + (size_t)p], b = use[(size_t)j * (size_t)np + (size_t)p];
        all += a && b, any += a || b;
    }
    return any > 0 ? (double)all / (double)any : 1.0;
}

static int bits(uint32_t m)
{
    int b = 0;
    for (; m; m &= m - 1) ++b;
    return b;
}

cs_status cs_kit_reuse_compute(const cs_kit_projection *pr, const cs_kit_element *el, int64_t nelements, int ndesigns,
                               const int64_t *el0, const int64_t *n, cs_kit_reuse *out, cs_error *err)
{
    CS_ASSERT(pr && out && (ndesigns < 1 || (el0 && n)) && (nelements == 0 || el));
    memset(out, 0, sizeof *out);
    if (ndesigns < 1) return cs_error_set(err, CS_ERR_INVALID, "kit reuse: %d designs (at least one)", ndesigns);
    for (int i = 0; i < ndesigns; ++i)
        if (el0[i] < 0 || n[i] < 0 || el0[i] + n[i] > nelements)
            return cs_error_set(err, CS_ERR_INVALID, "kit reuse: design %d: elements %lld..%lld outside the %lld", i,
                                (long long)el0[i], (long long)(el0[i] + n[i]), (long long)nelements);
    const int64_t *c = cs_kit_projection_assignment(pr);
    int64_t nlin = cs_kit_projection_nparts(pr, CS_KIT_LINEAR), np = nlin + cs_kit_projection_nparts(pr, CS_KIT_END);
    int nsub = ndesigns <= CS_KIT_REUSE_SUBSET_DESIGNS ? ndesigns - 1 : 0;
    bool *use = cs_calloc((size_t)ndesigns * (size_t)np + 1, sizeof(bool));
    out->pairwise = cs_malloc(sizeof(double) * (size_t)ndesigns * (size_t)ndesigns);
    out->subset_mean = cs_malloc(sizeof(double) * (size_t)(nsub + 1));
    if (!use || !out->pairwise || !out->subset_mean) {
        cs_free(use);
        cs_kit_reuse_free(out);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    out->ndesigns = ndesigns, out->nsubsets = nsub;
    for (int i = 0; i < ndesigns; ++i)
        for (int64_t j = el0[i]; j < el0[i] + n[i]; ++j) {
            ++out->pieces;
            if (el[j].kind == CS_KIT_ANGULAR) continue;
            use[(size_t)i * (size_t)np + (size_t)(c[j] + (el[j].kind == CS_KIT_END ? nlin : 0))] = true;
        }
    double sum = 0;
    for (int i = 0; i < ndesigns; ++i)
        for (int j = 0; j < ndesigns; ++j) {
            double J = jaccard2(use, np, i, j);
            sum += j > i ? J : 0;
            out->pairwise[(size_t)i * (size_t)ndesigns + (size_t)j] = J;
        }
    int npairs = ndesigns * (ndesigns - 1) / 2;
    out->mean = npairs ? sum / npairs : 1.0;
    for (int k = 2; k < nsub + 2; ++k) {
        double s = 0;
        int64_t cnt = 0;
        for (uint32_t mask = 0; mask < (1u << ndesigns); ++mask)
            if (bits(mask) == k) s += jaccard(use, np, ndesigns, mask), ++cnt;
        out->subset_mean[k - 2] = s / (double)cnt;
    }
    cs_free(use);
    return CS_OK;
}

void cs_kit_reuse_free(cs_kit_reuse *r)
{
    if (!r) return;
    cs_free(r->pairwise);
    cs_free(r->subset_mean);
    memset(r, 0, sizeof *r);
}
