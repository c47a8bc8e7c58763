/* Modes of a linkage: the lumped mass in the reduced variables and the lowest eigenpairs of the
 * reduced Hessian (see include/cshell/linkage_modes.h). */
#include <math.h>
#include <string.h>

#include "cshell/linkage_modes.h"
#include "linkage/linkage_internal.h"

cs_linkage_modes_def cs_linkage_modes_def_default(void)
{
    return (cs_linkage_modes_def){.metric = CS_MODES_UNIT_MASS, .fixed = NULL, .eigen = cs_eigen_def_default()};
}

/* m[i] += w (∂p/∂q_i)² for every current-mode variable q_i that the plain variable p expands into. */
static void add_expanded(const cs_linkage *lk, int64_t plain, double w, double *m)
{
    int64_t idx[3];
    double c[3];
    int nt = csi_lk_expand(lk, plain, idx, c);
    for (int t = 0; t < nt; ++t) m[idx[t]] += w * c[t] * c[t];
}

cs_status cs_linkage_lumped_mass(cs_linkage *lk, bool unit_density, double *m, cs_error *err)
{
    if (!lk || !m) return cs_error_set(err, CS_ERR_INVALID, "linkage mass: NULL linkage or m");
    int64_t nx = 0;
    for (int64_t s = 0; s < lk->ns; ++s) nx = lk->segs[s].nx > nx ? lk->segs[s].nx : nx;
    double *mr = cs_malloc(sizeof(double) * (size_t)nx);
    if (!mr) return cs_error_set(err, CS_ERR_NOMEM, "linkage mass: out of memory");
    memset(m, 0, sizeof(double) * (size_t)lk->nvars);
    csi_lk_to_plain(lk, lk->q, lk->qp); /* the joint maps' Jacobians at the accepted state */
    for (int64_t s = 0; s < lk->ns; ++s) {
        const csi_lk_segment *sg = &lk->segs[s];
        cs_rod_lumped_mass(sg->rod, unit_density, mr);
        /* M_q = diag(Jᵀ M_rod J): a free rod variable is one q entry; within one joint each current-
         * mode variable enters through one joint variable u, so (∂x_r/∂q_i)² = (J[r][u] c)². */
        for (int64_t a = 0; a < sg->nx; ++a)
            if (sg->map[a] >= 0) add_expanded(lk, sg->map[a], mr[a], m);
        for (int k = 0; k < 2; ++k) {
            double J[CS_JOINT_END_NX][CS_JV_N];
            int64_t idx[CS_JOINT_END_NX], j = sg->joint[k];
            if (!csi_lk_end_map(lk, sg, k, idx, J)) continue;
            for (int r = 0; r < CS_JOINT_END_NX; ++r)
                for (int u = 0; u < CS_JV_N; ++u)
                    if (J[r][u] != 0.0) add_expanded(lk, CS_JV_N * j + u, mr[idx[r]] * J[r][u] * J[r][u], m);
        }
    }
    cs_free(mr);
    return CS_OK;
}

struct cs_linkage_modes {
    cs_modes_metric metric;
    int64_t n, nfree;
    int64_t *free_idx; /* nfree */
    cs_sparse *h;      /* the full Hessian when assembled here (pattern of the linkage) */
    cs_sparse *hf;     /* reduced Hessian */
    int64_t *map;      /* hf->values[k] = h->values[map[k]] */
    double *mass;      /* n: lumped mass of every variable */
    double *mass_f;    /* nfree */
    double *vec;       /* nfree × (columns allocated): reduced eigenvectors */
    int ncols;
    cs_eigen *eig;
};

void cs_linkage_modes_destroy(cs_linkage_modes **m)
{
    if (!m || !*m) return;
    cs_linkage_modes *p = *m;
    cs_free(p->free_idx);
    cs_sparse_destroy(&p->h);
    cs_sparse_destroy(&p->hf);
    cs_free(p->map);
    cs_free(p->mass);
    cs_free(p->mass_f);
    cs_free(p->vec);
    cs_eigen_destroy(&p->eig);
    cs_free(p);
    *m = NULL;
}

cs_linkage_modes *cs_linkage_modes_create(const cs_linkage *lk, const cs_linkage_modes_def *def, cs_error *err)
{
    cs_error scratch; /* err may be NULL: the creators below report their status in it */
    if (!err) err = &scratch;
    cs_linkage_modes_def d = def ? *def : cs_linkage_modes_def_default();
    if (!lk) {
        cs_error_set(err, CS_ERR_INVALID, "linkage modes: NULL linkage");
        return NULL;
    }
    if (d.metric != CS_MODES_IDENTITY && d.metric != CS_MODES_MASS && d.metric != CS_MODES_UNIT_MASS) {
        cs_error_set(err, CS_ERR_INVALID, "linkage modes: unknown metric %d", (int)d.metric);
        return NULL;
    }
    const bool *fixed = d.fixed ? d.fixed : cs_linkage_fixed(lk);
    cs_linkage_modes *m = cs_calloc(1, sizeof *m);
    if (!m) {
        cs_error_set(err, CS_ERR_NOMEM, "linkage modes: out of memory");
        return NULL;
    }
    m->metric = d.metric;
    m->n = cs_linkage_nvars(lk);
    for (int64_t i = 0; i < m->n; ++i) m->nfree += !fixed[i];
    bool *keep = cs_malloc(sizeof(bool) * (size_t)m->n);
    m->free_idx = cs_malloc(sizeof(int64_t) * (size_t)(m->nfree > 0 ? m->nfree : 1));
    m->mass = cs_malloc(sizeof(double) * (size_t)m->n);
    m->mass_f = cs_malloc(sizeof(double) * (size_t)(m->nfree > 0 ? m->nfree : 1));
    m->h = cs_linkage_hessian_pattern(lk, err);
    cs_status st = CS_OK;
    if (!keep || !m->free_idx || !m->mass || !m->mass_f) st = cs_error_set(err, CS_ERR_NOMEM, "linkage modes: out of memory");
    else if (!m->h) st = err->status;
    else if (m->nfree < 2) st = cs_error_set(err, CS_ERR_INVALID, "linkage modes: fewer than 2 free variables");
    if (st == CS_OK) {
        for (int64_t i = 0, k = 0; i < m->n; ++i) {
            keep[i] = !fixed[i];
            if (keep[i]) m->free_idx[k++] = i;
        }
        m->hf = cs_sparse_submatrix(m->h, keep, &m->map, err);
        if (!m->hf) st = err->status;
    }
    if (st == CS_OK && !(m->eig = cs_eigen_create(&d.eigen, err))) st = err->status;
    cs_free(keep);
    if (st != CS_OK) cs_linkage_modes_destroy(&m);
    return m;
}

/* M_ff of the metric at the accepted state into m->mass_f (NULL for the identity). */
static cs_status reduced_mass(cs_linkage_modes *m, cs_linkage *lk, const double **mass, cs_error *err)
{
    *mass = NULL;
    if (m->metric == CS_MODES_IDENTITY) return CS_OK;
    cs_status st = cs_linkage_lumped_mass(lk, m->metric == CS_MODES_UNIT_MASS, m->mass, err);
    if (st != CS_OK) return st;
    for (int64_t k = 0; k < m->nfree; ++k) {
        int64_t i = m->free_idx[k];
        if (!(m->mass[i] > 0))
            return cs_error_set(err, CS_ERR_INVALID, "linkage modes: variable %lld has no mass (a material without "
                                "density?): use the unit mass metric", (long long)i);
        m->mass_f[k] = m->mass[i];
    }
    *mass = m->mass_f;
    return CS_OK;
}

cs_status cs_linkage_modes_lowest(cs_linkage_modes *m, cs_linkage *lk, const cs_sparse *hessian, int nev,
                                  double *values, double *modes, cs_eigen_report *report, cs_error *err)
{
    if (!m || !lk || !values) return cs_error_set(err, CS_ERR_INVALID, "linkage modes: NULL argument");
    if (cs_linkage_nvars(lk) != m->n) return cs_error_set(err, CS_ERR_INVALID, "linkage modes: made for another linkage");
    if (nev < 1 || nev >= m->nfree)
        return cs_error_set(err, CS_ERR_INVALID, "linkage modes: nev = %d must be in [1, %lld)", nev, (long long)m->nfree);
    if (hessian && (hessian->n != m->h->n || hessian->nnz != m->h->nnz))
        return cs_error_set(err, CS_ERR_INVALID, "linkage modes: the Hessian does not have the linkage's pattern");
    cs_status st = CS_OK;
    if (!hessian) {
        st = cs_linkage_hessian(lk, cs_linkage_state(lk), m->h, err);
        if (st != CS_OK) return st;
        csi_lk_chart_hessian(lk, m->h); /* as cs_linkage_model's, in the sliding planes' charts */
        hessian = m->h;
    }
    cs_sparse_submatrix_update(hessian, m->map, m->hf);
    const double *mass = NULL;
    if ((st = reduced_mass(m, lk, &mass, err)) != CS_OK) return st;
    if (modes && nev > m->ncols) {
        double *v = cs_realloc(m->vec, sizeof(double) * (size_t)m->nfree * (size_t)nev);
        if (!v) return cs_error_set(err, CS_ERR_NOMEM, "linkage modes: out of memory");
        m->vec = v, m->ncols = nev;
    }
    st = cs_eigen_lowest(m->eig, m->hf, mass, nev, values, modes ? m->vec : NULL, report, err);
    if (st != CS_OK || !modes) return st;
    memset(modes, 0, sizeof(double) * (size_t)m->n * (size_t)nev);
    for (int c = 0; c < nev; ++c)
        for (int64_t k = 0; k < m->nfree; ++k)
            modes[(size_t)c * (size_t)m->n + (size_t)m->free_idx[k]] = m->vec[(size_t)c * (size_t)m->nfree + (size_t)k];
    /* back from the charts to q; the lumped mass of a joint position is isotropic (the same for its
     * three coordinates), so the metric is the same in both */
    for (int c = 0; c < nev; ++c) csi_lk_chart_vector(lk, modes + (size_t)c * (size_t)m->n);
    return CS_OK;
}

cs_status cs_linkage_lowest_modes(cs_linkage *lk, const cs_linkage_modes_def *def, int nev, double *values,
                                  double *modes, cs_eigen_report *report, cs_error *err)
{
    cs_error scratch;
    if (!err) err = &scratch;
    cs_linkage_modes *m = cs_linkage_modes_create(lk, def, err);
    if (!m) return err->status;
    cs_status st = cs_linkage_modes_lowest(m, lk, NULL, nev, values, modes, report, err);
    cs_linkage_modes_destroy(&m);
    return st;
}

/* ---- a push along a mode (branch switching: cs_linkage_deploy, the kit's buckled assemblies) ---- */

double cs_linkage_line_point(cs_linkage *lk, const double *qc, const double *dir, double a, double *out)
{
    /* the model's retraction keeps the edge lengths that a straight move would stretch, so that the
     * line follows the inextensible mode */
    cs_model m = cs_linkage_model(lk);
    int64_t n = cs_linkage_nvars(lk);
    for (int64_t i = 0; i < n; ++i) out[i] = qc[i] + a * dir[i];
    if (m.retract) m.retract(m.ctx, qc, out, NULL);
    double e = cs_linkage_energy(lk, out, NULL);
    return isfinite(e) ? e : INFINITY;
}

/* The even part ½ (E(a) + E(−a)) of the energy along the retracted line through qc along dir. */
static double even_energy(cs_linkage *lk, const double *qc, const double *dir, double a, double *work)
{
    return 0.5 * (cs_linkage_line_point(lk, qc, dir, a, work) + cs_linkage_line_point(lk, qc, dir, -a, work));
}

/* docs/equations.md "Modes and branch switching": the pitchfork's normal form E(a) ≈ E0 + ½ λ a² +
 * E4 a⁴ / 24 along the mode is minimal at a* = sqrt(−6 λ / E4). Rather than estimating E4 by fourth
 * differences (they lose most digits at small amplitudes, and a straight line's E4 holds the
 * stretching the buckled branch avoids), a* minimizes the even part of the energy along the
 * retracted line (its odd part, the gradient of a point that is not an equilibrium or an
 * imperfection such as stacked rods, would favour one side): doublings from a displacement of 1e-7
 * of the size until it rises again (at most a quarter of the size), then golden sections. Without
 * a decrease: the smallest push. */
double cs_linkage_branch_amplitude(cs_linkage *lk, const double *qc, const double *dir, double size, double *work)
{
    double dmax = 0.0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) dmax = fmax(dmax, fabs(dir[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c]));
    if (!(dmax > 0)) dmax = 1.0;
    double a0 = 1e-7 * size / dmax, amax = 0.25 * size / dmax, e0 = cs_linkage_line_point(lk, qc, dir, 0.0, work);
    double a_best = 0.0, e_best = e0, a_next = 0.0;
    for (double a = a0; a <= amax; a *= 2.0) {
        double e = even_energy(lk, qc, dir, a, work);
        if (e < e_best) a_best = a, e_best = e, a_next = 2.0 * a;
        else if (a_best > 0) {
            a_next = a;
            break;
        }
    }
    if (!(a_best > 0)) return a0;
    /* golden sections on [a_best / 2, a_next] (the minimum is bracketed by its neighbours) */
    const double g = 0.5 * (sqrt(5.0) - 1.0);
    double lo = 0.5 * a_best, hi = a_next, x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = even_energy(lk, qc, dir, x1, work), f2 = even_energy(lk, qc, dir, x2, work);
    for (int it = 0; it < 12; ++it) {
        if (f1 < f2) hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = even_energy(lk, qc, dir, x1, work);
        else lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = even_energy(lk, qc, dir, x2, work);
    }
    double a = f1 < f2 ? x1 : x2;
    return fmin(f1, f2) < e_best ? a : a_best;
}
