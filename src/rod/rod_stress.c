/* The one definition of von Mises stress of a rod state and its derivatives (thesis Appendix A.3;
 * design note in include/cshell/stress.h, docs/equations.md "Stress").
 *
 * A vertex value is σ_i = Σ_j l̄^j σ^j / Σ_j l̄^j over its incident edges j, σ^j the section's maximum
 * at edge j's strain (ε^j, s^j (κ^j − κ̄^j)/ℓ̄_i, s^j (m_i − m̄_i)/ℓ̄_i). Its derivatives chain the
 * section's gradient at the maximizing sample (cs_section_max_von_mises_grad) through the strains:
 * ε^j through the edge vector (t^j/l̄^j), κ^j and m_i through the rod's own stencil gradients
 * (csi_rod_stencil_strain_gradients: the same derivative code as the bending and twisting energy),
 * and the rest quantities l̄ (strain, ℓ̄_i, the weights), κ̄_i and m̄_i (through κ̄^j), s^j directly. */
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

/* The transpose of that map's derivative for edge j: with T = tan(m̄/2), κ̄^j = (κ̄_0 − σ T κ̄_1,
 * σ T κ̄_0 + κ̄_1), σ = ±1, and dT/dm̄ = (1 + T²)/2; r = ∂/∂κ̄^j, added into gk (2) and *gm. */
static void rest_edge_curvatures_vjp(const double kbar[2], double mbar, int j, const double r[2], double gk[2],
                                     double *gm)
{
    double sg = j == 0 ? 1.0 : -1.0, T = tan(0.5 * mbar);
    gk[0] += r[0] + sg * T * r[1];
    gk[1] += -sg * T * r[0] + r[1];
    *gm += sg * (r[1] * kbar[0] - r[0] * kbar[1]) * 0.5 * (1 + T * T);
}

static bool material_valid(const cs_stress_material *m)
{
    return m->section && isfinite(m->youngs) && m->youngs > 0 && isfinite(m->shear) && m->shear > 0;
}

/* Stress on edge j's section for strain e, with the edge's section scale s (coordinates scale by s,
 * so curvature and twist act multiplied by s); grad (optional): the gradient in the scaled strain. */
static double edge_stress(const cs_stress_material *m, double scale, cs_section_strain e, cs_section_strain *grad)
{
    e.kappa[0] *= scale, e.kappa[1] *= scale, e.twist *= scale;
    return cs_section_max_von_mises_grad(m->section, m->youngs, m->shear, &e, grad);
}

/* The strains of vertex i's incident edges: interior vertices both edges with their own curvature,
 * the ends their end edge's axial strain only. */
typedef struct vertex_strains {
    bool interior;
    int64_t stencil;        /* interior: the vertex's stencil (rod_internal.h) */
    int n;                  /* incident edges, in rod order */
    int64_t edge[2];
    cs_section_strain e[2]; /* before the section scale */
    double len[2], vor;     /* deformed edge lengths; ℓ̄_i (1 at the ends) */
    csi_rod_stencil st;     /* interior: the stencil */
    csi_rod_frame f;        /* end: the edge's frame */
} vertex_strains;

static bool strains_at(const cs_rod *rod, const double *x, int64_t i, vertex_strains *v)
{
    const double *lbar = cs_rod_rest_lengths(rod);
    double kappa[2][2] = {{0, 0}, {0, 0}}, kref[2][2] = {{0, 0}, {0, 0}}, twist = 0;
    int64_t k = csi_rod_vertex_stencil(rod, i);
    v->interior = k > 0;
    v->stencil = k;
    v->vor = 1;
    if (v->interior) {
        if (!csi_rod_stencil_at(rod, x, k, &v->st)) return false;
        v->edge[0] = k - 1, v->edge[1] = csi_rod_stencil_edge(rod, k);
        for (int j = 0; j < 2; ++j) {
            kappa[j][0] = v3_dot(v->st.kb, v->st.f[j].d2);
            kappa[j][1] = -v3_dot(v->st.kb, v->st.f[j].d1);
            v->len[j] = v->st.f[j].l;
        }
        double mbar = cs_rod_rest_twists(rod)[k - 1];
        rest_edge_curvatures(cs_rod_rest_curvatures(rod) + 2 * (k - 1), mbar, kref);
        twist = v->st.m - mbar;
        v->vor = 0.5 * (lbar[v->edge[0]] + lbar[v->edge[1]]);
        v->n = 2;
    } else {
        v->edge[0] = i == 0 ? 0 : rod->ne - 1;
        if (!csi_rod_edge_frame(rod, x, v->edge[0], &v->f)) return false;
        v->len[0] = v->f.l;
        v->n = 1;
    }
    for (int k = 0; k < v->n; ++k)
        v->e[k] = (cs_section_strain){.axial = v->len[k] / lbar[v->edge[k]] - 1.0,
                                      .kappa = {(kappa[k][0] - kref[k][0]) / v->vor, (kappa[k][1] - kref[k][1]) / v->vor},
                                      .twist = twist / v->vor};
    return true;
}

/* Length-weighted average of the incident edges' stresses sig; grad (optional): their gradients. */
static double vertex_value(const cs_rod *rod, const cs_stress_material *mat, const vertex_strains *v, double sig[2],
                           cs_section_strain grad[2])
{
    const double *lbar = cs_rod_rest_lengths(rod), *scale = cs_rod_section_scales(rod);
    double sum = 0, wsum = 0;
    for (int k = 0; k < v->n; ++k) {
        int64_t e = v->edge[k];
        sig[k] = edge_stress(&mat[e], scale[e], v->e[k], grad ? &grad[k] : NULL);
        sum += lbar[e] * sig[k];
        wsum += lbar[e];
    }
    return sum / wsum;
}

/* gx += w ∂σ_i/∂x, gp += w ∂σ_i/∂p (either may be NULL) for the vertex i of strains v, with value sv
 * (header note). */
static void vertex_vjp(const cs_rod *rod, const vertex_strains *v, const double sig[2],
                       const cs_section_strain g[2], double sv, double w, double *gx, double *gp)
{
    int64_t i = v->stencil;
    const double *lbar = cs_rod_rest_lengths(rod), *scale = cs_rod_section_scales(rod);
    int64_t ne = rod->ne, ni = rod->ni;
    double W = 0, gy[8] = {0, 0, 0, 0, 0, 0, 0, 0}, dvor = 0, gk[2][2][8], gm[8], gkbar[2] = {0, 0}, gmbar = 0;
    for (int k = 0; k < v->n; ++k) W += lbar[v->edge[k]];
    if (v->interior && gx) csi_rod_stencil_strain_gradients(&v->st, gk, gm);
    for (int k = 0; k < v->n; ++k) {
        int64_t e = v->edge[k];
        double a = w * lbar[e] / W, ga = a * g[k].axial, s = scale[e];
        const double *t = v->interior ? v->st.f[k].t : v->f.t;
        if (gx) { /* ε = l/l̄ − 1: ∂ε/∂e = t/l̄ (edge k of the stencil, or the end edge) */
            for (int c = 0; c < 3; ++c) {
                double d = ga / lbar[e] * t[c];
                if (v->interior) gy[3 * k + c] += d;
                else gx[3 * e + c] -= d, gx[3 * (e + 1) + c] += d;
            }
        }
        if (gp) gp[e] += -ga * v->len[k] / (lbar[e] * lbar[e]) + w * (sig[k] - sv) / W;
        if (!v->interior) continue;
        /* κ' = s (κ^k − κ̄^k)/ℓ̄_i and τ' = s (m − m̄)/ℓ̄_i */
        double bk[2] = {a * s / v->vor * g[k].kappa[0], a * s / v->vor * g[k].kappa[1]};
        double bt = a * s / v->vor * g[k].twist;
        for (int c = 0; gx && c < 8; ++c) gy[c] += bk[0] * gk[k][0][c] + bk[1] * gk[k][1][c] + bt * gm[c];
        if (!gp) continue;
        gp[ne + 3 * ni + e] += a * (g[k].kappa[0] * v->e[k].kappa[0] + g[k].kappa[1] * v->e[k].kappa[1] +
                                    g[k].twist * v->e[k].twist);
        dvor -= bk[0] * v->e[k].kappa[0] + bk[1] * v->e[k].kappa[1] + bt * v->e[k].twist;
        const double r[2] = {-bk[0], -bk[1]};
        rest_edge_curvatures_vjp(cs_rod_rest_curvatures(rod) + 2 * (i - 1), cs_rod_rest_twists(rod)[i - 1], k, r,
                                 gkbar, &gmbar);
        gmbar -= bt;
    }
    if (v->interior && gx) csi_rod_stencil_gradient_add(rod, i, gy, gx);
    if (v->interior && gp) { /* ℓ̄_i = (l̄^{i−1} + l̄^i)/2 */
        gp[v->edge[0]] += 0.5 * dvor, gp[v->edge[1]] += 0.5 * dvor;
        gp[ne + 2 * (i - 1)] += gkbar[0], gp[ne + 2 * (i - 1) + 1] += gkbar[1];
        gp[ne + 2 * ni + (i - 1)] += gmbar;
    }
}

static cs_status check_inputs(const cs_rod *rod, const double *x, const cs_stress_material *edge_materials,
                              cs_error *err)
{
    if (!rod || !x || !edge_materials) return cs_error_set(err, CS_ERR_INVALID, "von_mises: NULL rod, state or materials");
    for (int64_t e = 0; e < rod->ne; ++e)
        if (!material_valid(&edge_materials[e]))
            return cs_error_set(err, CS_ERR_INVALID, "von_mises: edge %lld needs a section and finite E, G > 0",
                                (long long)e);
    if (!cs_all_finite(x, (size_t)cs_rod_nvars(rod)))
        return cs_error_set(err, CS_ERR_INVALID, "von_mises: state contains NaN or Inf");
    return CS_OK;
}

/* Every vertex (w NULL) or those with a non-zero weight: value into per_vertex, the VJP into gx, gp. */
static cs_status walk(const cs_rod *rod, const double *x, const cs_stress_material *mat, const double *w,
                      double *per_vertex, double *max, double *gx, double *gp, cs_error *err)
{
    double worst = 0;
    for (int64_t i = 0; i < rod->nv; ++i) {
        if (w && w[i] == 0) continue;
        vertex_strains v;
        double sig[2], val = NAN;
        cs_section_strain g[2];
        bool ok = strains_at(rod, x, i, &v);
        if (ok) val = vertex_value(rod, mat, &v, sig, w ? g : NULL);
        if (!ok || !isfinite(val))
            return cs_error_set(err, CS_ERR_NUMERIC, "von_mises: degenerate geometry or non-finite stress at vertex %lld",
                                (long long)i);
        if (per_vertex) per_vertex[i] = val;
        worst = fmax(worst, val);
        if (w) vertex_vjp(rod, &v, sig, g, val, w[i], gx, gp);
    }
    if (max) *max = worst;
    return CS_OK;
}

cs_status cs_rod_von_mises(const cs_rod *rod, const double *x, const cs_stress_material *edge_materials,
                           double *per_vertex, double *max, cs_error *err)
{
    cs_error_clear(err);
    cs_status st = check_inputs(rod, x, edge_materials, err);
    return st != CS_OK ? st : walk(rod, x, edge_materials, NULL, per_vertex, max, NULL, NULL, err);
}

cs_status cs_rod_von_mises_vjp(const cs_rod *rod, const double *x, const cs_stress_material *edge_materials,
                               const double *w, double *gx, double *gp, cs_error *err)
{
    cs_error_clear(err);
    cs_status st = check_inputs(rod, x, edge_materials, err);
    if (st != CS_OK) return st;
    if (!w || !cs_all_finite(w, (size_t)rod->nv))
        return cs_error_set(err, CS_ERR_INVALID, "von_mises: the vertex weights are NULL or not finite");
    return walk(rod, x, edge_materials, w, NULL, NULL, gx, gp, err);
}
