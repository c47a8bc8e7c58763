/* Von Mises stresses of a linkage state (thesis Appendix A.3; EQUATIONS.md "Stress"; see
 * include/cshell/deploy.h). Per rod vertex, per incident edge j: the strain of that edge
 * (axial l^j/l̄^j − 1; the vertex's curvature (κ_i − κ̄_i)/ℓ̄_i and twist (m_i − m̄_i)/ℓ̄_i,
 * zero at rod ends) goes to cs_section_max_von_mises; the vertex value is the average over
 * the incident edges weighted by their rest lengths. A section scale s^j (rod.h) scales the
 * section coordinates (u, v) and ∇ψ by s^j, which is the same as scaling κ and τ by s^j. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"

int64_t cs_linkage_von_mises_count(const cs_linkage *lk)
{
    int64_t n = 0;
    for (int64_t s = 0; lk && s < cs_linkage_nsegments(lk); ++s) n += cs_rod_nvertices(cs_linkage_segment_rod(lk, s));
    return n;
}

static double edge_length(const double *x, int64_t e)
{
    double d0 = x[3 * e + 3] - x[3 * e], d1 = x[3 * e + 4] - x[3 * e + 1], d2 = x[3 * e + 5] - x[3 * e + 2];
    return sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

cs_status cs_linkage_von_mises(cs_linkage *lk, const double *q, const cs_stress_material *materials,
                               double *per_vertex, double *max, cs_error *err)
{
    cs_error_clear(err);
    if (!lk || !q || !materials) return cs_error_set(err, CS_ERR_INVALID, "von_mises: NULL linkage, q or materials");
    int64_t ns = cs_linkage_nsegments(lk);
    if (!cs_all_finite(q, (size_t)cs_linkage_nvars(lk)))
        return cs_error_set(err, CS_ERR_INVALID, "von_mises: q contains NaN or Inf");
    int64_t cap_x = 0, cap_p = 0;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_stress_material *m = &materials[s];
        if (!m->section || !(isfinite(m->youngs) && m->youngs > 0) || !(isfinite(m->shear) && m->shear > 0))
            return cs_error_set(err, CS_ERR_INVALID,
                                "von_mises: material of segment %lld needs a section and finite E, G > 0",
                                (long long)s);
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        if (cs_rod_nvars(rod) > cap_x) cap_x = cs_rod_nvars(rod);
        if (cs_rod_nparams(rod) > cap_p) cap_p = cs_rod_nparams(rod);
    }
    double *x = cs_malloc(sizeof(double) * (size_t)(cap_x + cap_p + 1));
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "von_mises: out of memory");
    double *p = x + cap_x, worst = 0.0;
    int64_t out = 0;
    cs_status st = CS_OK;
    for (int64_t s = 0; s < ns && st == CS_OK; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        const cs_stress_material *m = &materials[s];
        if (!cs_linkage_rod_state(lk, q, s, x)) {
            st = cs_error_set(err, CS_ERR_NUMERIC, "von_mises: degenerate geometry in segment %lld", (long long)s);
            break;
        }
        cs_rod_params_get(rod, p);
        int64_t nv = cs_rod_nvertices(rod), ne = nv - 1, ni = nv - 2;
        const double *lbar = p, *kbar = p + ne, *mbar = p + ne + 2 * ni, *scale = p + ne + 3 * ni;
        for (int64_t i = 0; i < nv; ++i) {
            double kappa[2] = {0, 0}, twist = 0, len_bar = 1;
            if (i > 0 && i < nv - 1) {
                cs_rod_vertex_strain(rod, x, i, kappa, &twist);
                len_bar = 0.5 * (lbar[i - 1] + lbar[i]);
                kappa[0] -= kbar[2 * (i - 1)], kappa[1] -= kbar[2 * (i - 1) + 1], twist -= mbar[i - 1];
            }
            double sum = 0, wsum = 0;
            for (int64_t e = i - 1; e <= i; ++e) {
                if (e < 0 || e >= ne) continue;
                cs_section_strain sn = {.axial = edge_length(x, e) / lbar[e] - 1.0,
                                        .kappa = {scale[e] * kappa[0] / len_bar, scale[e] * kappa[1] / len_bar},
                                        .twist = scale[e] * twist / len_bar};
                sum += lbar[e] * cs_section_max_von_mises(m->section, m->youngs, m->shear, &sn);
                wsum += lbar[e];
            }
            double v = sum / wsum;
            if (!isfinite(v)) {
                st = cs_error_set(err, CS_ERR_NUMERIC, "von_mises: non-finite stress in segment %lld", (long long)s);
                break;
            }
            if (per_vertex) per_vertex[out] = v;
            ++out;
            worst = fmax(worst, v);
        }
    }
    cs_free(x);
    if (st == CS_OK && max) *max = worst;
    return st;
}
