/* Rotational joint map and its first and second derivatives (see joint.h).
 *
 * Material angle of a joint edge. The rod's reference director a of the edge is the
 * time-parallel transport of its source a_s from the source tangent to the current tangent
 * τ = σ t_X (Bergou 2010 §4), b = τ × a, and d2 = -sin θ a + cos θ b. Requiring d2 = n gives
 *   θ = atan2(-n·a, n·b).
 * At the source (τ = τ_s), with first variations τ_u and the right-handed frame (τ, d1, d2),
 * d1 = d2 × τ = n × τ: the transport derivative is a_u = -(a·τ_u) τ, b_u = -(b·τ_u) τ, so
 *   θ_u = -d1·n_u.
 * Expanding the transport to second order, P a = a - δ_a τ - ½ δ_a² a - ½ δ_a δ_b b + O(δ³)
 * (δ = τ - τ_s, δ_a = a·δ, δ_b = b·δ), and the same for b with a and b exchanged; using
 * n·τ ≡ 0 (so n_u·τ = -n·τ_u) and collecting terms,
 *   θ_uv = -½ [(n·τ_u)(d1·τ_v) + (n·τ_v)(d1·τ_u)] - d1·n_uv
 * (τ_uv drops out because n·τ ≡ 0 at the source). Derived here for this map; the tests
 * (tests/test_linkage.c) check every term against finite differences of the energy. */
#include "linkage/joint.h"

#include <math.h>
#include <string.h>

#include "geom/vec3.h"
#include "rod/rod_internal.h"

/* o = R(ω) v, rotation by |ω| about ω/|ω| (Rodrigues). */
static void rotate_by_vector(const double omega[3], const double v[3], double o[3])
{
    double a = v3_norm(omega);
    if (!(a > 0)) {
        v3_copy(v, o);
        return;
    }
    double k[3];
    v3_scale(omega, 1.0 / a, k);
    v3_rotate(k, a, v, o);
}

/* Sign of the opening-angle rotation of each slot: t_A turns by -α/2, t_B by +α/2. */
static double slot_sign(int slot) { return slot == 0 ? -1.0 : 1.0; }

void csi_joint_frame(const csi_joint *j, const double *v, double t[2][3], double n[3])
{
    const double *omega = v + CS_JV_OMEGA, alpha = v[CS_JV_ALPHA];
    for (int s = 0; s < 2; ++s) {
        double w[3];
        v3_rotate(j->src_n, slot_sign(s) * 0.5 * alpha, j->src_t, w);
        rotate_by_vector(omega, w, t[s]);
    }
    rotate_by_vector(omega, j->src_n, n);
}

void csi_joint_fold(csi_joint *j, double *v)
{
    double *omega = v + CS_JV_OMEGA;
    rotate_by_vector(omega, j->src_t, j->src_t);
    rotate_by_vector(omega, j->src_n, j->src_n);
    /* Gram-Schmidt against round-off drift over many folds. */
    v3_normalize(j->src_n);
    v3_axpy(j->src_t, -v3_dot(j->src_t, j->src_n), j->src_n, j->src_t);
    v3_normalize(j->src_t);
    v3_set(omega, 0, 0, 0);
}

/* Vertex order along the segment: the joint edge is (lo, hi) = (p - σe/2, p + σe/2). */
void csi_joint_end_indices(const csi_joint_end *e, const cs_rod *rod, int64_t idx[CS_JOINT_END_NX])
{
    for (int c = 0; c < 6; ++c) idx[c] = 3 * e->edge + c;
    idx[6] = cs_rod_theta_index(rod, e->edge);
}

bool csi_joint_end_place(const csi_joint *j, const double *v, const csi_joint_end *e, const cs_rod *rod,
                        double *x)
{
    double t[2][3], n[3];
    csi_joint_frame(j, v, t, n);
    double len = v[CS_JV_LEN + e->slot];
    if (!(len > 0) || !isfinite(len)) return false;
    double tau[3];
    v3_scale(t[e->slot], e->sigma, tau);
    double *lo = x + 3 * e->edge, *hi = lo + 3;
    for (int c = 0; c < 3; ++c) {
        double mid = v[CS_JV_P + c] + e->offset * n[c];
        lo[c] = mid - 0.5 * len * tau[c];
        hi[c] = mid + 0.5 * len * tau[c];
    }
    /* Reference director exactly as csi_rod_edge_frame builds it (transport, re-orthonormalize). */
    const double *ts = rod->src_t + 3 * e->edge, *as = rod->src_a + 3 * e->edge;
    if (!(v3_dot(ts, tau) > -1.0 + 1e-12)) return false;
    double a[3], b[3];
    v3_transport(ts, tau, as, a);
    v3_axpy(a, -v3_dot(a, tau), tau, a);
    v3_normalize(a);
    v3_cross(tau, a, b);
    double th = atan2(-v3_dot(n, a), v3_dot(n, b));
    th += 2 * CS_PI * round((e->theta_ref - th) / (2 * CS_PI));
    x[cs_rod_theta_index(rod, e->edge)] = th;
    return isfinite(th) && cs_all_finite(lo, 6);
}

void csi_joint_end_derivatives(const csi_joint *j, const double *v, const csi_joint_end *e,
                              double J[CS_JOINT_END_NX][CS_JV_N], const double *w,
                              double W[CS_JV_N][CS_JV_N])
{
    double t2[2][3], n[3];
    csi_joint_frame(j, v, t2, n); /* ω = 0 is assumed: then n = n_s */
    const double *t = t2[e->slot], sg = slot_sign(e->slot), sig = e->sigma;
    double len = v[CS_JV_LEN + e->slot];
    double tau[3], d1[3], nxt[3];
    v3_scale(t, sig, tau);
    v3_cross(n, tau, d1);
    v3_cross(n, t, nxt);
    /* First variations of t, n and ℓ along each joint variable u. */
    double tu[CS_JV_N][3], nu[CS_JV_N][3], lu[CS_JV_N];
    memset(tu, 0, sizeof tu), memset(nu, 0, sizeof nu), memset(lu, 0, sizeof lu);
    for (int i = 0; i < 3; ++i) {
        double ei[3] = {0, 0, 0};
        ei[i] = 1;
        v3_cross(ei, t, tu[CS_JV_OMEGA + i]);
        v3_cross(ei, n, nu[CS_JV_OMEGA + i]);
    }
    v3_scale(nxt, 0.5 * sg, tu[CS_JV_ALPHA]); /* ∂/∂α R_n(±α/2) t = ±½ n × t */
    lu[CS_JV_LEN + e->slot] = 1;
    /* Rows: first vertex p + o n - σe/2, second vertex p + o n + σe/2 (e = ℓ t), then θ. */
    double off = e->offset;
    for (int u = 0; u < CS_JV_N; ++u) {
        double eu[3];
        for (int c = 0; c < 3; ++c) eu[c] = lu[u] * t[c] + len * tu[u][c];
        for (int c = 0; c < 3; ++c) {
            double pu = (u == CS_JV_P + c) ? 1.0 : 0.0;
            J[c][u] = pu + off * nu[u][c] - 0.5 * sig * eu[c];
            J[3 + c][u] = pu + off * nu[u][c] + 0.5 * sig * eu[c];
        }
        J[6][u] = -v3_dot(d1, nu[u]);
    }
    if (!w) return;
    /* W_uv = (σ/2) (w_hi - w_lo)·e_uv + o (w_lo + w_hi)·n_uv + w_θ θ_uv, with
     * e_uv = ℓ_u t_v + ℓ_v t_u + ℓ t_uv. */
    double dw[3], sw[3];
    for (int c = 0; c < 3; ++c) dw[c] = 0.5 * sig * (w[3 + c] - w[c]), sw[c] = off * (w[3 + c] + w[c]);
    double wth = w[6];
    double ntu[CS_JV_N], dtu[CS_JV_N]; /* n·τ_u and d1·τ_u */
    for (int u = 0; u < CS_JV_N; ++u) {
        ntu[u] = sig * v3_dot(n, tu[u]);
        dtu[u] = sig * v3_dot(d1, tu[u]);
    }
    for (int u = 0; u < CS_JV_N; ++u)
        for (int q = u; q < CS_JV_N; ++q) {
            double tuv[3] = {0, 0, 0}, nuv[3] = {0, 0, 0};
            bool ou = u >= CS_JV_OMEGA && u < CS_JV_ALPHA, oq = q >= CS_JV_OMEGA && q < CS_JV_ALPHA;
            if (ou && oq) {
                /* ½ (e_a × (e_b × v) + e_b × (e_a × v)) = ½ (v_a e_b + v_b e_a) - δ_ab v. */
                int a = u - CS_JV_OMEGA, b = q - CS_JV_OMEGA;
                for (int c = 0; c < 3; ++c) {
                    double eab = (a == b) ? 1.0 : 0.0;
                    double ea = (c == a), eb = (c == b);
                    tuv[c] = 0.5 * (t[a] * eb + t[b] * ea) - eab * t[c];
                    nuv[c] = 0.5 * (n[a] * eb + n[b] * ea) - eab * n[c];
                }
            } else if (ou && q == CS_JV_ALPHA) {
                double ea[3] = {0, 0, 0};
                ea[u - CS_JV_OMEGA] = 1;
                v3_cross(ea, tu[CS_JV_ALPHA], tuv); /* e_a × ∂t/∂α */
            } else if (u == CS_JV_ALPHA && q == CS_JV_ALPHA) {
                v3_scale(t, -0.25, tuv); /* (±½)² rotation about n: -¼ t */
            }
            double euv[3];
            for (int c = 0; c < 3; ++c) euv[c] = lu[u] * tu[q][c] + lu[q] * tu[u][c] + len * tuv[c];
            double th = -0.5 * (ntu[u] * dtu[q] + ntu[q] * dtu[u]) - v3_dot(d1, nuv);
            double val = v3_dot(dw, euv) + v3_dot(sw, nuv) + wth * th;
            W[u][q] += val;
            if (q != u) W[q][u] += val;
        }
}
