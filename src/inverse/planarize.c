/* The planarization objective (thesis eq. 3.6) with its gradient, the metrics of a layout, and the
 * solve through cs_opt_minimize on scaled variables (cshell/planarize.h, design note). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "geom/vec3.h"
#include "inverse/planarize_internal.h"

cs_status cs_planarize_eval(cs_planarize *p, const double *x, cs_planarize_terms *terms, double *grad, cs_error *err)
{
    CS_ASSERT(p && x);
    int64_t nj = p->nj;
    if (!cs_all_finite(x, 4 * (size_t)nj)) return cs_error_set(err, CS_ERR_INVALID, "planarize: the variables are not finite");
    if (!csi_plan_surface(p, x)) return cs_error_set(err, CS_NOT_CONVERGED, "planarize: the surface has no normal at a joint");
    double *gflat = grad, *guv = grad ? grad + 2 * nj : NULL;
    if (grad) {
        memset(grad, 0, sizeof(double) * 4 * (size_t)nj);
        memset(p->gbar, 0, sizeof(double) * 3 * (size_t)nj);
    }
    cs_planarize_terms t;
    csi_plan_geometry_terms(p, x, &t, gflat, grad ? p->gbar : NULL, guv);
    double lambda;
    t.eq = 0; /* without its weight, E_eq is not needed (the metrics compute it for the residual) */
    cs_status st = p->def.w_eq > 0 ? csi_plan_equilibrium(p, x, &t.eq, &lambda, gflat, grad ? p->gbar : NULL, err) : CS_OK;
    if (st != CS_OK) return st;
    t.total = t.len + t.alpha + t.eq + t.bnd;
    if (!isfinite(t.total)) return cs_error_set(err, CS_NOT_CONVERGED, "planarize: the objective is not finite");
    if (grad) /* c̄ = S(u, v): the chain to the parameters */
        for (int64_t j = 0; j < nj; ++j) {
            const cs_surface_point *s = &p->pts[j].s;
            guv[2 * j] += v3_dot(p->gbar + 3 * j, s->Su), guv[2 * j + 1] += v3_dot(p->gbar + 3 * j, s->Sv);
        }
    if (terms) *terms = t;
    return CS_OK;
}

cs_status cs_planarize_measure(cs_planarize *p, const double *x, cs_planarize_metrics *m, cs_error *err)
{
    CS_ASSERT(p && x && m);
    memset(m, 0, sizeof *m);
    cs_planarize_terms t;
    cs_status st = cs_planarize_eval(p, x, &t, NULL, err);
    if (st != CS_OK) return st;
    double lambda;
    st = csi_plan_equilibrium(p, x, &t.eq, &lambda, NULL, NULL, err);
    if (st != CS_OK) return st;
    m->torque = lambda;
    for (int64_t j = 0; j < p->nj; ++j) {
        double f = v3_norm(p->r + 3 * j);
        m->force_max = fmax(m->force_max, f), m->force_mean += f / (double)p->nj;
    }
    for (int64_t k = 0; k < p->ne; ++k) {
        int64_t a = p->edges[2 * k], b = p->edges[2 * k + 1];
        double ds[3], lf = hypot(x[2 * b] - x[2 * a], x[2 * b + 1] - x[2 * a + 1]);
        v3_sub(p->cbar + 3 * b, p->cbar + 3 * a, ds);
        double dev = fabs(lf - v3_norm(ds)) / v3_norm(ds);
        m->length_dev_max = fmax(m->length_dev_max, dev), m->length_dev_mean += dev / (double)p->ne;
    }
    /* angles and constraints into the evaluation's scratch (3 nj entries each: na, nq <= nj) */
    CS_ASSERT(p->na <= 3 * p->nj && p->nq <= 3 * p->nj);
    csi_plan_flat_angles(p, x, p->galpha);
    m->flat_angle_min = INFINITY, m->flat_angle_max = -INFINITY;
    for (int64_t k = 0; k < p->na; ++k)
        m->flat_angle_min = fmin(m->flat_angle_min, p->galpha[k]), m->flat_angle_max = fmax(m->flat_angle_max, p->galpha[k]);
    m->deployed_angle_mean = csi_plan_mean_angle(p);
    cs_planarize_constraints(p, x, p->hr, NULL);
    m->min_constraint = INFINITY;
    for (int64_t q = 0; q < p->nq; ++q) m->min_constraint = fmin(m->min_constraint, p->hr[q]);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* The solve: z = [c / h | u (cols − 1), v (rows − 1)] */

typedef struct solve_ctx {
    cs_planarize *p;
    double *x;
    bool (*on_iteration)(void *ctx, const cs_opt_iteration *it); /* the caller's, or NULL */
    void *ctx;
} solve_ctx;

static bool solve_iteration(void *ctx, const cs_opt_iteration *it)
{
    solve_ctx *s = ctx;
    return s->on_iteration(s->ctx, it);
}

static void z_to_x(const cs_planarize *p, const double *z, double *x)
{
    int64_t nj = p->nj;
    for (int64_t k = 0; k < 2 * nj; ++k) x[k] = p->h * z[k];
    for (int64_t k = 0; k < 2 * nj; ++k) x[2 * nj + k] = z[2 * nj + k] / p->zscale[k % 2];
}

static cs_status solve_eval(void *ctx, const double *z, double *f, double *grad, double *c, double *jac, cs_error *err)
{
    solve_ctx *s = ctx;
    cs_planarize *p = s->p;
    int64_t nj = p->nj, n = 4 * nj;
    z_to_x(p, z, s->x);
    cs_planarize_terms t;
    cs_status st = cs_planarize_eval(p, s->x, &t, grad, err);
    if (st != CS_OK) return st == CS_NOT_CONVERGED || st == CS_ERR_INVALID ? CS_NOT_CONVERGED : st;
    *f = t.total;
    if (grad) {
        for (int64_t k = 0; k < 2 * nj; ++k) grad[k] *= p->h;
        for (int64_t k = 0; k < 2 * nj; ++k) grad[2 * nj + k] /= p->zscale[k % 2];
    }
    if (c) cs_planarize_constraints(p, s->x, c, jac);
    if (jac)
        for (int64_t q = 0; q < p->nq; ++q)
            for (int64_t k = 0; k < 2 * nj; ++k) jac[q * n + k] *= p->h;
    return CS_OK;
}

cs_surface *cs_planarize_mesh_surface(const cs_trimesh *mesh, const char *name, cs_error *err)
{
    if (cs_trimesh_uvs(mesh)) return cs_surface_from_mesh(mesh, name, err);
    int64_t nv = cs_trimesh_nvertices(mesh);
    double *uv = cs_malloc(sizeof(double) * 2 * (size_t)nv);
    if (!uv) return cs_error_set(err, CS_ERR_NOMEM, "out of memory"), NULL;
    cs_surface *s = NULL;
    cs_status st = cs_mesh_square_chart(nv, cs_trimesh_vertices(mesh), cs_trimesh_ntriangles(mesh),
                                        cs_trimesh_triangles(mesh), uv, err);
    if (st == CS_OK) {
        cs_trimesh_def d = cs_trimesh_def_default();
        d.nvertices = nv, d.vertices = cs_trimesh_vertices(mesh);
        d.ntriangles = cs_trimesh_ntriangles(mesh), d.triangles = cs_trimesh_triangles(mesh), d.uvs = uv;
        cs_trimesh *charted = cs_trimesh_create(&d, err);
        s = charted ? cs_surface_from_mesh(charted, name, err) : NULL;
        cs_trimesh_destroy(&charted);
    } else {
        char msg[CS_ERROR_MSG_LEN];
        snprintf(msg, sizeof msg, "%s", err->message);
        cs_error_set(err, st, "%s: no texture coordinates (vt), and no chart onto the unit square: %s", name, msg);
    }
    cs_free(uv);
    return s;
}

cs_opt_def cs_planarize_opt_def_default(void)
{
    cs_opt_def d = cs_opt_def_default();
    d.ftol_rel = 1e-9;
    return d;
}

cs_status cs_planarize_solve(cs_planarize *p, const cs_opt_def *opt, double *x, cs_opt_report *report, cs_error *err)
{
    return cs_planarize_solve_watched(p, opt, NULL, NULL, x, report, err);
}

cs_status cs_planarize_solve_watched(cs_planarize *p, const cs_opt_def *opt,
                                     bool (*on_iteration)(void *ctx, const cs_opt_iteration *it), void *ctx, double *x,
                                     cs_opt_report *report, cs_error *err)
{
    CS_ASSERT(p && x && report);
    int64_t nj = p->nj, n = 4 * nj;
    cs_opt_def def = opt ? *opt : cs_planarize_opt_def_default();
    double *z = cs_malloc(sizeof(double) * (size_t)n), *lo = cs_malloc(sizeof(double) * (size_t)n);
    double *hi = cs_malloc(sizeof(double) * (size_t)n), *xb = cs_malloc(sizeof(double) * (size_t)n);
    cs_status st = CS_OK;
    if (!z || !lo || !hi || !xb) st = cs_error_set(err, CS_ERR_NOMEM, "planarize: out of memory");
    if (st == CS_OK) {
        for (int64_t k = 0; k < 2 * nj; ++k) {
            z[k] = x[k] / p->h, lo[k] = -INFINITY, hi[k] = INFINITY;
            int64_t u = 2 * nj + k;
            z[u] = x[u] * p->zscale[k % 2], lo[u] = 0, hi[u] = p->zscale[k % 2];
        }
        solve_ctx sc = {p, xb, on_iteration, ctx};
        cs_opt_problem prob = {.n = n, .m = (int)p->nq, .lower = lo, .upper = hi, .ctx = &sc, .eval = solve_eval,
                               .on_iteration = on_iteration ? solve_iteration : NULL};
        st = cs_opt_minimize(&prob, &def, z, report, err);
        z_to_x(p, z, x);
    }
    cs_free(z), cs_free(lo), cs_free(hi), cs_free(xb);
    return st;
}
