/* Von Mises stresses of a linkage state and their derivatives: cs_rod_von_mises (and its VJP) on every
 * segment (the one definition, include/cshell/stress.h), each segment's edges with the segment's
 * material. The state-space VJP of a segment is a rod-space vector, pulled back to q through the
 * joint maps and the average-angle variables exactly as the energy's gradient is (csi_lk_pull_back,
 * csi_lk_gradient_from_plain), so the joint variables' chain rules live in one place. */
#include <math.h>
#include <string.h>

#include "cshell/stress.h"
#include "linkage/linkage_internal.h"

int64_t cs_linkage_von_mises_count(const cs_linkage *lk)
{
    int64_t n = 0;
    for (int64_t s = 0; lk && s < cs_linkage_nsegments(lk); ++s) n += cs_rod_nvertices(cs_linkage_segment_rod(lk, s));
    return n;
}

/* Every segment at q (stored frames): the values (w NULL) or the VJP with weights w (gq, gp, either
 * NULL; gq needs an accepted q). */
static cs_status each_segment(cs_linkage *lk, const double *q, const cs_stress_material *materials, const double *w,
                              double *per_vertex, double *max, double *gq, double *gp, cs_error *err)
{
    cs_error_clear(err);
    if (!lk || !q || !materials) return cs_error_set(err, CS_ERR_INVALID, "von_mises: NULL linkage, q or materials");
    if (!cs_all_finite(q, (size_t)lk->nvars))
        return cs_error_set(err, CS_ERR_INVALID, "von_mises: q contains NaN or Inf");
    cs_status st = gq ? csi_lk_check_accepted(lk, q, err) : CS_OK;
    if (st != CS_OK) return st;
    int64_t cap_e = 0;
    for (int64_t s = 0; s < lk->ns; ++s)
        if (cs_rod_nedges(lk->segs[s].rod) > cap_e) cap_e = cs_rod_nedges(lk->segs[s].rod);
    cs_stress_material *em = cs_malloc(sizeof *em * (size_t)cap_e);
    if (!em) return cs_error_set(err, CS_ERR_NOMEM, "von_mises: out of memory");
    csi_lk_to_plain(lk, q, lk->qp);
    if (gq) memset(lk->gp, 0, sizeof(double) * (size_t)lk->nvars);
    if (gp) memset(gp, 0, sizeof(double) * (size_t)cs_linkage_nparams(lk));
    double worst = 0;
    int64_t out = 0;
    for (int64_t s = 0; s < lk->ns && st == CS_OK; ++s) {
        csi_lk_segment *sg = &lk->segs[s];
        const cs_rod *rod = sg->rod;
        if (!csi_lk_place(lk, lk->qp, s, sg->x)) {
            st = cs_error_set(err, CS_ERR_NUMERIC, "von_mises: degenerate geometry in segment %lld", (long long)s);
            break;
        }
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) em[e] = materials[s];
        double m = 0;
        cs_error e2;
        if (w) {
            if (gq) memset(sg->g, 0, sizeof(double) * (size_t)sg->nx);
            st = cs_rod_von_mises_vjp(rod, sg->x, em, w + out, gq ? sg->g : NULL, gp, &e2);
            if (st == CS_OK && gq) csi_lk_pull_back(lk, sg, NULL, sg->g, lk->gp);
        } else {
            st = cs_rod_von_mises(rod, sg->x, em, per_vertex ? per_vertex + out : NULL, &m, &e2);
        }
        if (st != CS_OK) cs_error_set(err, st, "segment %lld: %s", (long long)s, e2.message);
        out += cs_rod_nvertices(rod);
        if (gp) gp += cs_rod_nparams(rod);
        worst = m > worst ? m : worst;
    }
    cs_free(em);
    if (st == CS_OK && max) *max = worst;
    if (st == CS_OK && gq) csi_lk_gradient_from_plain(lk, lk->gp, gq);
    return st;
}

cs_status cs_linkage_von_mises(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                               double *per_vertex, double *max, cs_error *err)
{
    return each_segment(lk, q, materials, NULL, per_vertex, max, NULL, NULL, err);
}

cs_status cs_linkage_von_mises_vjp(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                                   const double *w, double *gq, double *gp, cs_error *err)
{
    if (!w) return cs_error_set(err, CS_ERR_INVALID, "von_mises: NULL vertex weights");
    return each_segment(lk, q, materials, w, NULL, NULL, gq, gp, err);
}

double cs_linkage_utilization(const cs_linkage *lk, const double *per_vertex, const double *yield, double *rod_util,
                              double *vertex_util)
{
    double worst = NAN;
    for (int64_t r = 0; rod_util && r < lk->nrods; ++r) rod_util[r] = NAN;
    int64_t o = 0;
    for (int64_t s = 0; s < lk->ns; ++s) {
        int64_t nv = cs_rod_nvertices(lk->segs[s].rod);
        bool has = yield[s] > 0 && isfinite(yield[s]);
        for (int64_t v = 0; v < nv; ++v, ++o) {
            double u = has ? per_vertex[o] / yield[s] : 0.0;
            if (vertex_util) vertex_util[o] = u;
            if (!has) continue;
            double *ru = rod_util ? &rod_util[lk->segs[s].rod_index] : NULL;
            if (ru && !(*ru >= u)) *ru = u;
            if (!(worst >= u)) worst = u;
        }
    }
    return worst;
}
