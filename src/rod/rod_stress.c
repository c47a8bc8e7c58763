/* The one definition of von Mises stress of a rod state (thesis Appendix A.3; design note in
 * include/cshell/stress.h). */
#include <math.h>

#include "cshell/stress.h"
#include "geom/vec3.h"
#include "rod/rod_internal.h"

/* Per-edge rest curvature of the two edges of a vertex from its averaged-frame rest curvature
 * κ̄ and rest twist m̄: κ̄^{i−1} = R(m̄/2) κ̄ / cos(m̄/2), κ̄^i = R(−m̄/2) κ̄ / cos(m̄/2) (stress.h). */
static void rest_edge_curvatures(const double kbar[2], double mbar, double out[2][2])
{
    double c = cos(0.5 * mbar), s = sin(0.5 * mbar);
    for (int j = 0; j < 2; ++j) {
        double sg = j == 0 ? 1.0 : -1.0;
        out[j][0] = (c * kbar[0] - sg * s * kbar[1]) / c;
        out[j][1] = (sg * s * kbar[0] + c * kbar[1]) / c;
    }
}

static bool material_valid(const cs_stress_material *m)
{
    return m->section && isfinite(m->youngs) && m->youngs > 0 && isfinite(m->shear) && m->shear > 0;
}

/* Stress on edge j's section for strain e, with the edge's section scale s (coordinates scale by s,
 * so curvature and twist act multiplied by s). */
static double edge_stress(const cs_stress_material *m, double scale, cs_section_strain e)
{
    e.kappa[0] *= scale, e.kappa[1] *= scale, e.twist *= scale;
    return cs_section_max_von_mises(m->section, m->youngs, m->shear, &e);
}

/* Length-weighted average over the incident edges of vertex i (interior vertices: both edges
 * with their own curvature; ends: the end edge's axial strain only). False when degenerate. */
static bool vertex_stress(const cs_rod *rod, const double *x, const cs_stress_material *mat, int64_t i,
                          double *out)
{
    const double *lbar = cs_rod_rest_lengths(rod), *scale = cs_rod_section_scales(rod);
    int64_t ne = rod->ne;
    double kappa[2][2] = {{0, 0}, {0, 0}}, kref[2][2] = {{0, 0}, {0, 0}}, twist = 0, vor = 1, len[2] = {0, 0};
    bool interior = i > 0 && i < rod->nv - 1;
    if (interior) {
        csi_rod_stencil s;
        if (!csi_rod_stencil_at(rod, x, i, &s)) return false;
        for (int j = 0; j < 2; ++j) {
            kappa[j][0] = v3_dot(s.kb, s.f[j].d2);
            kappa[j][1] = -v3_dot(s.kb, s.f[j].d1);
            len[j] = s.f[j].l;
        }
        double mbar = cs_rod_rest_twists(rod)[i - 1];
        rest_edge_curvatures(cs_rod_rest_curvatures(rod) + 2 * (i - 1), mbar, kref);
        twist = s.m - mbar;
        vor = 0.5 * (lbar[i - 1] + lbar[i]);
    } else {
        int64_t j = i == 0 ? 0 : ne - 1;
        csi_rod_frame f;
        if (!csi_rod_edge_frame(rod, x, j, &f)) return false;
        len[i == 0 ? 1 : 0] = f.l;
    }
    double sum = 0, wsum = 0;
    for (int k = 0; k < 2; ++k) {
        int64_t e = i - 1 + k;
        if (e < 0 || e >= ne) continue;
        cs_section_strain sn = {.axial = len[k] / lbar[e] - 1.0,
                                .kappa = {(kappa[k][0] - kref[k][0]) / vor, (kappa[k][1] - kref[k][1]) / vor},
                                .twist = twist / vor};
        sum += lbar[e] * edge_stress(&mat[e], scale[e], sn);
        wsum += lbar[e];
    }
    *out = sum / wsum;
    return isfinite(*out);
}

cs_status cs_rod_von_mises(const cs_rod *rod, const double *x, const cs_stress_material *edge_materials,
                           double *per_vertex, double *max, cs_error *err)
{
    cs_error_clear(err);
    if (!rod || !x || !edge_materials) return cs_error_set(err, CS_ERR_INVALID, "von_mises: NULL rod, state or materials");
    for (int64_t e = 0; e < rod->ne; ++e)
        if (!material_valid(&edge_materials[e]))
            return cs_error_set(err, CS_ERR_INVALID, "von_mises: edge %lld needs a section and finite E, G > 0",
                                (long long)e);
    if (!cs_all_finite(x, (size_t)cs_rod_nvars(rod)))
        return cs_error_set(err, CS_ERR_INVALID, "von_mises: state contains NaN or Inf");
    double worst = 0;
    for (int64_t i = 0; i < rod->nv; ++i) {
        double v;
        if (!vertex_stress(rod, x, edge_materials, i, &v))
            return cs_error_set(err, CS_ERR_NUMERIC, "von_mises: degenerate geometry or non-finite stress at vertex %lld",
                                (long long)i);
        if (per_vertex) per_vertex[i] = v;
        worst = fmax(worst, v);
    }
    if (max) *max = worst;
    return CS_OK;
}
