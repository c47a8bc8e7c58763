/* The planarization's grid (cshell/planarize.h, design note): topology from the lattice families
 * on the unit square read as (u, v), the family orientation, edges, quadrilaterals, joints on two
 * curves, the boundary, the initialization of thesis §3.6, and the rods of E_eq. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "design/planar_map.h"
#include "geom/vec3.h"
#include "inverse/planarize_internal.h"

cs_planarize_def cs_planarize_def_default(void)
{
    cs_planarize_def d;
    memset(&d, 0, sizeof d);
    d.topology = CS_PLAN_ISOLINES;
    d.rows = d.cols = 10;
    d.shear_deg = 60;
    d.w_len = 5e3, d.w_alpha = 5, d.w_eq = 1e-2, d.w_bnd = 5; /* thesis §3.6 */
    d.area_eps = 1e-5;
    return d;
}

const char *cs_plan_topology_name(cs_plan_topology t) { return t == CS_PLAN_DIAGONAL ? "b" : "a"; }

bool cs_plan_topology_from_name(const char *name, cs_plan_topology *out)
{
    if (!name || (strcmp(name, "a") && strcmp(name, "b"))) return false;
    *out = name[0] == 'a' ? CS_PLAN_ISOLINES : CS_PLAN_DIAGONAL;
    return true;
}

static cs_status check_def(const cs_planarize_def *d, cs_error *err)
{
    int64_t lo = d->topology == CS_PLAN_DIAGONAL ? 3 : 2;
    if ((unsigned)d->topology > 1) return cs_error_set(err, CS_ERR_INVALID, "planarize: unknown topology");
    if (d->rows < lo || d->cols < lo || d->rows > 200 || d->cols > 200)
        return cs_error_set(err, CS_ERR_INVALID, "planarize: rows %lld, cols %lld: each must be in %lld..200 for topology %s",
                            (long long)d->rows, (long long)d->cols, (long long)lo, cs_plan_topology_name(d->topology));
    if (!(d->shear_deg > 0 && d->shear_deg < 180))
        return cs_error_set(err, CS_ERR_INVALID, "planarize: shear angle %g deg is outside (0, 180)", d->shear_deg);
    double w[4] = {d->w_len, d->w_alpha, d->w_eq, d->w_bnd};
    for (int k = 0; k < 4; ++k)
        if (!(w[k] >= 0 && w[k] < 1e100)) return cs_error_set(err, CS_ERR_INVALID, "planarize: weights must be finite and >= 0");
    if (!(d->area_eps >= 0 && d->area_eps < 0.01))
        return cs_error_set(err, CS_ERR_INVALID, "planarize: area epsilon %g is outside [0, 0.01)", d->area_eps);
    const cs_rod_edge_props *e = &d->props;
    if (!(e->EA > 0 && e->B[0] > 0 && e->B[2] > 0 && e->GJ > 0 && e->B[0] * e->B[2] > e->B[1] * e->B[1]) ||
        !isfinite(e->EA + e->B[0] + e->B[1] + e->B[2] + e->GJ))
        return cs_error_set(err, CS_ERR_INVALID, "planarize: the beam properties (EA, B, GJ) must be set, positive and finite");
    return CS_OK;
}

void cs_planarize_destroy(cs_planarize **pp)
{
    if (!pp || !*pp) return;
    cs_planarize *p = *pp;
    for (int64_t c = 0; p->rods && c < p->nc; ++c) cs_rod_destroy(&p->rods[c]);
    for (int64_t c = 0; p->hess && c < p->nc; ++c) cs_sparse_destroy(&p->hess[c]);
    void *arrays[] = {p->cstart, p->cnodes, p->cfam, p->edges, p->quads, p->angles, p->boundary, p->bnodes,
                      p->btarget, p->x0, p->rods, p->hess, p->pts, p->cbar, p->gbar, p->r, p->galpha, p->hr,
                      p->rod_x, p->rod_g, p->rod_p, p->rod_gp, p->rod_w, p->rod_tmp, p->rod_H, p->rod_F, p->rod_theta,
                      p->theta_start};
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; ++k) cs_free(arrays[k]);
    cs_free(p);
    *pp = NULL;
}

/* The curves of L with family A (the one turning counter-clockwise onto B in uv) first. */
static bool take_curves(cs_planarize *p, const cs_layout *L, const double *uv)
{
    double d[2][2] = {{0, 0}, {0, 0}};
    for (int f = 0; f < 2; ++f)
        for (int64_t c = 0; c < L->ncurves; ++c)
            if (L->family[c] == f) {
                const int64_t *n = L->curve_nodes + L->curve_start[c];
                d[f][0] = uv[2 * n[1]] - uv[2 * n[0]], d[f][1] = uv[2 * n[1] + 1] - uv[2 * n[0] + 1];
                break;
            }
    int a = d[0][0] * d[1][1] - d[0][1] * d[1][0] > 0 ? 0 : 1; /* the layout family that is A */
    p->nc = L->ncurves;
    p->cstart = cs_malloc(sizeof(int64_t) * (size_t)(p->nc + 1));
    p->cnodes = cs_malloc(sizeof(int64_t) * (size_t)L->curve_start[L->ncurves]);
    p->cfam = cs_malloc(sizeof(int) * (size_t)p->nc);
    if (!p->cstart || !p->cnodes || !p->cfam) return false;
    int64_t c = 0, k = 0;
    for (int f = 0; f < 2; ++f)
        for (int64_t s = 0; s < L->ncurves; ++s) {
            if ((L->family[s] == a) != (f == 0)) continue;
            p->cstart[c] = k, p->cfam[c] = f;
            for (int64_t m = L->curve_start[s]; m < L->curve_start[s + 1]; ++m) p->cnodes[k++] = L->curve_nodes[m];
            ++c;
        }
    p->cstart[c] = k;
    return true;
}

/* Edges, neighbours along each family, quadrilaterals, joints on two curves, the boundary. */
static bool build_topology(cs_planarize *p)
{
    int64_t nj = p->nj, *nb = cs_malloc(sizeof(int64_t) * 4 * (size_t)nj); /* A prev, A next, B prev, B next */
    p->ne = p->cstart[p->nc] - p->nc;
    p->edges = cs_malloc(sizeof(int64_t) * 2 * (size_t)p->ne);
    p->boundary = cs_calloc((size_t)nj, sizeof(bool));
    if (!nb || !p->edges || !p->boundary) {
        cs_free(nb);
        return false;
    }
    for (int64_t k = 0; k < 4 * nj; ++k) nb[k] = -1;
    int64_t e = 0;
    for (int64_t c = 0; c < p->nc; ++c) {
        const int64_t *n = p->cnodes + p->cstart[c], m = p->cstart[c + 1] - p->cstart[c];
        int f = p->cfam[c];
        p->boundary[n[0]] = p->boundary[n[m - 1]] = true;
        for (int64_t i = 0; i + 1 < m; ++i, ++e) {
            p->edges[2 * e] = n[i], p->edges[2 * e + 1] = n[i + 1];
            nb[4 * n[i] + 2 * f + 1] = n[i + 1], nb[4 * n[i + 1] + 2 * f] = n[i];
        }
    }
    p->nq = p->na = p->nb = 0;
    for (int pass = 0; pass < 2; ++pass) {
        int64_t q = 0, a = 0, b = 0;
        for (int64_t j = 0; j < nj; ++j) {
            const int64_t *s = nb + 4 * j;
            int64_t an = s[1], bn = s[3];
            if (an >= 0 && bn >= 0 && nb[4 * an + 3] >= 0 && nb[4 * an + 3] == nb[4 * bn + 1]) {
                if (pass) {
                    int64_t *o = p->quads + 4 * q;
                    o[0] = j, o[1] = an, o[2] = nb[4 * an + 3], o[3] = bn;
                }
                ++q;
            }
            bool on_a = s[0] >= 0 || s[1] >= 0, on_b = s[2] >= 0 || s[3] >= 0;
            if (on_a && on_b) {
                if (pass) {
                    int64_t *o = p->angles + 5 * a;
                    o[0] = j;
                    for (int k = 0; k < 4; ++k) o[1 + k] = s[k] >= 0 ? s[k] : j;
                }
                ++a;
            }
            if (p->boundary[j]) {
                if (pass) p->bnodes[b] = j;
                ++b;
            }
        }
        if (!pass) {
            p->nq = q, p->na = a, p->nb = b;
            p->quads = cs_malloc(sizeof(int64_t) * 4 * (size_t)(q + 1));
            p->angles = cs_malloc(sizeof(int64_t) * 5 * (size_t)(a + 1));
            p->bnodes = cs_malloc(sizeof(int64_t) * (size_t)(b + 1));
            if (!p->quads || !p->angles || !p->bnodes) {
                cs_free(nb);
                return false;
            }
        }
    }
    cs_free(nb);
    return true;
}

/* The initialization (§3.6): the grid on the surface, the flat joints an affine image of the
 * uv-grid with the family directions at shear_deg and each family's edges as long as its mean
 * edge on the surface. */
static cs_status initialize(cs_planarize *p, const double *uv, cs_error *err)
{
    int64_t nj = p->nj;
    p->x0 = cs_malloc(sizeof(double) * 4 * (size_t)nj);
    p->btarget = cs_malloc(sizeof(double) * 3 * (size_t)(p->nb + 1));
    if (!p->x0 || !p->btarget) return cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
    double *c = p->x0, *w = p->x0 + 2 * nj;
    memcpy(w, uv, sizeof(double) * 2 * (size_t)nj);
    if (!csi_plan_surface(p, p->x0)) return cs_error_set(err, CS_ERR_INVALID, "planarize: the surface has no normal at a grid point");
    double sum[2] = {0, 0}, duv[2][2] = {{0, 0}, {0, 0}};
    int64_t cnt[2] = {0, 0};
    p->l0 = 0;
    for (int64_t k = 0; k < p->nc; ++k) {
        int f = p->cfam[k];
        for (int64_t m = p->cstart[k]; m + 1 < p->cstart[k + 1]; ++m) {
            int64_t a = p->cnodes[m], b = p->cnodes[m + 1];
            double d[3];
            v3_sub(p->cbar + 3 * b, p->cbar + 3 * a, d);
            double l = v3_norm(d);
            sum[f] += l, cnt[f] += 1, p->l0 += l;
            if (cnt[f] == 1) duv[f][0] = uv[2 * b] - uv[2 * a], duv[f][1] = uv[2 * b + 1] - uv[2 * a + 1];
        }
    }
    p->l0 /= (double)p->nc;
    p->h = (sum[0] + sum[1]) / (double)(cnt[0] + cnt[1]);
    if (!(p->l0 > 0) || !(sum[0] > 0) || !(sum[1] > 0))
        return cs_error_set(err, CS_ERR_INVALID, "planarize: the grid collapses on the surface");
    /* M = [L_A e_A, L_B e_B] [d_A d_B]⁻¹ */
    double g = p->def.shear_deg * CS_DEG, LA = sum[0] / (double)cnt[0], LB = sum[1] / (double)cnt[1];
    double F[2][2] = {{LA, LB * cos(g)}, {0, LB * sin(g)}};
    double det = duv[0][0] * duv[1][1] - duv[1][0] * duv[0][1];
    double inv[2][2] = {{duv[1][1] / det, -duv[1][0] / det}, {-duv[0][1] / det, duv[0][0] / det}};
    for (int64_t j = 0; j < nj; ++j) {
        double du = uv[2 * j] - 0.5, dv = uv[2 * j + 1] - 0.5;
        for (int r = 0; r < 2; ++r)
            c[2 * j + r] = (F[r][0] * inv[0][0] + F[r][1] * inv[1][0]) * du + (F[r][0] * inv[0][1] + F[r][1] * inv[1][1]) * dv;
    }
    for (int64_t b = 0; b < p->nb; ++b) v3_copy(p->cbar + 3 * p->bnodes[b], p->btarget + 3 * b);
    p->area = cs_surface_area(p->surface);
    p->aref = 0;
    for (int64_t q = 0; q < p->nq; ++q) {
        const int64_t *o = p->quads + 4 * q;
        double A = 0;
        for (int k = 0; k < 4; ++k) {
            const double *a = c + 2 * o[k], *b = c + 2 * o[(k + 1) % 4];
            A += 0.5 * (a[0] * b[1] - a[1] * b[0]);
        }
        p->aref += A / (double)p->nq;
    }
    if (!(p->area > 0) || !(p->aref > 0)) return cs_error_set(err, CS_ERR_INVALID, "planarize: the grid has no area");
    return CS_OK;
}

/* One rod per curve, at rest on the initial deployed joints (its reference frames are carried from
 * there; its rest quantities are set from the flat joints at each evaluation). */
static cs_status make_rods(cs_planarize *p, cs_error *err)
{
    p->rods = cs_calloc((size_t)p->nc, sizeof(cs_rod *));
    p->hess = cs_calloc((size_t)p->nc, sizeof(cs_sparse *));
    p->theta_start = cs_malloc(sizeof(int64_t) * (size_t)(p->nc + 1));
    int64_t maxnv = 0;
    for (int64_t c = 0; c < p->nc; ++c)
        if (p->cstart[c + 1] - p->cstart[c] > maxnv) maxnv = p->cstart[c + 1] - p->cstart[c];
    cs_rod_edge_props *props = cs_malloc(sizeof(cs_rod_edge_props) * (size_t)maxnv);
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)maxnv);
    cs_status st = CS_OK;
    if (!p->rods || !p->hess || !p->theta_start || !props || !pts) st = cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
    for (int64_t k = 0; k < maxnv && props; ++k) props[k] = p->def.props;
    if (st == CS_OK) p->theta_start[0] = 0;
    for (int64_t c = 0; c < p->nc && st == CS_OK; ++c) {
        int64_t nv = p->cstart[c + 1] - p->cstart[c];
        for (int64_t i = 0; i < nv; ++i) v3_copy(p->cbar + 3 * p->cnodes[p->cstart[c] + i], pts + 3 * i);
        cs_rod_def rd = cs_rod_def_default();
        rd.nv = nv, rd.rest_points = pts, rd.props = props;
        p->rods[c] = cs_rod_create(&rd, err);
        if (!p->rods[c]) st = err && err->status != CS_OK ? err->status : CS_ERR_NOMEM;
        if (st == CS_OK) {
            p->hess[c] = cs_rod_hessian_pattern(p->rods[c], err);
            if (!p->hess[c]) st = CS_ERR_NOMEM;
        }
        if (st == CS_OK) {
            int64_t n = cs_rod_nvars(p->rods[c]);
            if (n > p->maxvars) p->maxvars = n;
            int64_t np = cs_rod_nparams(p->rods[c]);
            if (np > p->maxvars) p->maxvars = np;
            p->theta_start[c + 1] = p->theta_start[c] + nv - 1;
        }
    }
    cs_free(props);
    cs_free(pts);
    return st;
}

static cs_status alloc_scratch(cs_planarize *p, cs_error *err)
{
    size_t nj = (size_t)p->nj, m = (size_t)p->maxvars;
    p->gbar = cs_malloc(sizeof(double) * 3 * nj);
    p->r = cs_malloc(sizeof(double) * 3 * nj);
    p->galpha = cs_malloc(sizeof(double) * 3 * nj);
    p->hr = cs_malloc(sizeof(double) * 3 * nj);
    double **v[] = {&p->rod_x, &p->rod_g, &p->rod_p, &p->rod_gp, &p->rod_w, &p->rod_tmp};
    bool ok = p->gbar && p->r && p->galpha && p->hr;
    for (size_t k = 0; k < sizeof v / sizeof v[0]; ++k) ok = (*v[k] = cs_malloc(sizeof(double) * m)) && ok;
    p->rod_H = cs_malloc(sizeof(double) * m * m);
    p->rod_F = cs_malloc(sizeof(double) * m * m);
    p->rod_theta = cs_calloc((size_t)p->theta_start[p->nc] + 1, sizeof(double));
    return ok && p->rod_H && p->rod_F && p->rod_theta ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
}

cs_planarize *cs_planarize_create(const cs_surface *s, const cs_planarize_def *def, cs_error *err)
{
    cs_error scratch; /* err may be NULL: the creators below report their status in it */
    if (!err) err = &scratch;
    if (!s || !def) {
        cs_error_set(err, CS_ERR_INVALID, "planarize: NULL surface or definition");
        return NULL;
    }
    if (check_def(def, err) != CS_OK) return NULL;
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = def->cols, ld.ny = def->rows, ld.dx = 1.0 / (double)(def->cols - 1), ld.dy = 1.0 / (double)(def->rows - 1);
    ld.rhombic = def->topology == CS_PLAN_DIAGONAL, ld.control_points = 0;
    cs_layout L;
    memset(&L, 0, sizeof L);
    cs_status st = cs_layout_lattice(&ld, &L, err);
    cs_planarize *p = st == CS_OK ? cs_calloc(1, sizeof *p) : NULL;
    if (st == CS_OK && !p) st = cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
    double *uv = st == CS_OK ? cs_malloc(sizeof(double) * 2 * (size_t)L.nnodes) : NULL;
    if (st == CS_OK && !uv) st = cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
    if (st == CS_OK) {
        p->def = *def, p->surface = s, p->nj = L.nnodes;
        p->zscale[0] = (double)(def->cols - 1), p->zscale[1] = (double)(def->rows - 1);
        for (int64_t k = 0; k < 2 * L.nnodes; ++k) uv[k] = fmin(fmax(L.xy[k], 0.0), 1.0);
        p->pts = cs_malloc(sizeof(csi_plan_point) * (size_t)p->nj);
        p->cbar = cs_malloc(sizeof(double) * 3 * (size_t)p->nj);
        if (!p->pts || !p->cbar || !take_curves(p, &L, uv) || !build_topology(p))
            st = cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
    }
    if (st == CS_OK) st = initialize(p, uv, err);
    if (st == CS_OK) st = make_rods(p, err);
    if (st == CS_OK) st = alloc_scratch(p, err);
    cs_free(uv);
    cs_layout_free(&L);
    if (st != CS_OK) cs_planarize_destroy(&p);
    return p;
}

int64_t cs_planarize_njoints(const cs_planarize *p) { return p->nj; }
int64_t cs_planarize_nvars(const cs_planarize *p) { return 4 * p->nj; }
int64_t cs_planarize_ncurves(const cs_planarize *p) { return p->nc; }
int64_t cs_planarize_nedges(const cs_planarize *p) { return p->ne; }
int64_t cs_planarize_nquads(const cs_planarize *p) { return p->nq; }
const int64_t *cs_planarize_quads(const cs_planarize *p) { return p->quads; }
const double *cs_planarize_initial(const cs_planarize *p) { return p->x0; }
double cs_planarize_length_scale(const cs_planarize *p) { return p->l0; }

const int64_t *cs_planarize_curve(const cs_planarize *p, int64_t c, int64_t *n, int *family)
{
    CS_ASSERT(p && c >= 0 && c < p->nc);
    if (n) *n = p->cstart[c + 1] - p->cstart[c];
    if (family) *family = p->cfam[c];
    return p->cnodes + p->cstart[c];
}

bool cs_planarize_boundary(const cs_planarize *p, int64_t j)
{
    CS_ASSERT(p && j >= 0 && j < p->nj);
    return p->boundary[j];
}

cs_status cs_planarize_layout(const cs_planarize *p, const double *x, int64_t control_points, cs_layout *out,
                              cs_error *err)
{
    CS_ASSERT(p && x && out);
    memset(out, 0, sizeof *out);
    if (control_points < 0 || control_points > 100)
        return cs_error_set(err, CS_ERR_INVALID, "planarize layout: %lld control points per segment is outside 0..100",
                            (long long)control_points);
    if (!csi_layout_alloc(out, p->nj, p->nc, p->cstart[p->nc], control_points, 0))
        return cs_error_set(err, CS_ERR_NOMEM, "planarize layout: out of memory");
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int64_t j = 0; j < p->nj; ++j)
        for (int k = 0; k < 2; ++k) lo[k] = fmin(lo[k], x[2 * j + k]), hi[k] = fmax(hi[k], x[2 * j + k]);
    for (int64_t j = 0; j < p->nj; ++j)
        for (int k = 0; k < 2; ++k) out->xy[2 * j + k] = x[2 * j + k] - 0.5 * (lo[k] + hi[k]);
    memcpy(out->curve_start, p->cstart, sizeof(int64_t) * (size_t)(p->nc + 1));
    memcpy(out->curve_nodes, p->cnodes, sizeof(int64_t) * (size_t)p->cstart[p->nc]);
    memcpy(out->family, p->cfam, sizeof(int) * (size_t)p->nc);
    csi_layout_finish(out);
    return CS_OK;
}
