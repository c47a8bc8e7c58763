/* A single rod with supports and loads, exposed as a cs_model (see include/cshell/rod.h).
 * Supports are fixed variables (their values come from the state handed to the solver);
 * loads are linear potentials, so they add to the energy and gradient only. */
#include <stdlib.h>
#include <string.h>

#include "cshell/rod.h"
#include "geom/vec3.h"
#include "rod/rod_internal.h"

struct cs_rod_problem {
    cs_rod *rod;
    bool *fixed;           /* nvars */
    double gravity[3];     /* m/s² */
    int64_t nforces, cap;  /* point forces */
    int64_t *force_vertex; /* nforces */
    double *force;         /* 3 nforces */
};

cs_rod_problem *cs_rod_problem_create(cs_rod *rod, cs_error *err)
{
    if (!rod) {
        cs_error_set(err, CS_ERR_INVALID, "rod problem needs a rod");
        return NULL;
    }
    cs_rod_problem *p = cs_calloc(1, sizeof *p);
    if (p) p->fixed = cs_calloc((size_t)cs_rod_nvars(rod), sizeof(bool));
    if (!p || !p->fixed) {
        cs_free(p);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory creating a rod problem");
        return NULL;
    }
    p->rod = rod;
    return p;
}

void cs_rod_problem_destroy(cs_rod_problem **p)
{
    if (!p || !*p) return;
    cs_free((*p)->fixed), cs_free((*p)->force_vertex), cs_free((*p)->force);
    cs_free(*p);
    *p = NULL;
}

cs_rod *cs_rod_problem_rod(const cs_rod_problem *p) { return p->rod; }

static cs_status check_vertex(const cs_rod_problem *p, int64_t v, cs_error *err)
{
    if (v < 0 || v >= p->rod->nv)
        return cs_error_set(err, CS_ERR_INVALID, "vertex %lld is out of range (rod has %lld vertices)",
                            (long long)v, (long long)p->rod->nv);
    return CS_OK;
}

cs_status cs_rod_problem_pin(cs_rod_problem *p, int64_t vertex, const bool mask[3], cs_error *err)
{
    if (check_vertex(p, vertex, err) != CS_OK) return err ? err->status : CS_ERR_INVALID;
    for (int c = 0; c < 3; ++c)
        if (!mask || mask[c]) p->fixed[3 * vertex + c] = true;
    return CS_OK;
}

cs_status cs_rod_problem_fix_theta(cs_rod_problem *p, int64_t edge, cs_error *err)
{
    if (edge < 0 || edge >= p->rod->ne)
        return cs_error_set(err, CS_ERR_INVALID, "edge %lld is out of range (rod has %lld edges)",
                            (long long)edge, (long long)p->rod->ne);
    p->fixed[cs_rod_theta_index(p->rod, edge)] = true;
    return CS_OK;
}

cs_status cs_rod_problem_clamp(cs_rod_problem *p, int end, cs_error *err)
{
    if (end != 0 && end != 1) return cs_error_set(err, CS_ERR_INVALID, "clamp end must be 0 or 1");
    int64_t v = end == 0 ? 0 : p->rod->nv - 2;
    cs_rod_problem_pin(p, v, NULL, err);
    cs_rod_problem_pin(p, v + 1, NULL, err);
    return cs_rod_problem_fix_theta(p, end == 0 ? 0 : p->rod->ne - 1, err);
}

cs_status cs_rod_problem_add_force(cs_rod_problem *p, int64_t vertex, const double f[3], cs_error *err)
{
    if (check_vertex(p, vertex, err) != CS_OK) return err ? err->status : CS_ERR_INVALID;
    if (!cs_all_finite(f, 3)) return cs_error_set(err, CS_ERR_INVALID, "force contains NaN or Inf");
    if (p->nforces == p->cap) {
        int64_t cap = p->cap ? 2 * p->cap : 8;
        int64_t *fv = cs_realloc(p->force_vertex, sizeof(int64_t) * (size_t)cap);
        if (fv) p->force_vertex = fv;
        double *ff = cs_realloc(p->force, sizeof(double) * 3 * (size_t)cap);
        if (ff) p->force = ff;
        if (!fv || !ff) return cs_error_set(err, CS_ERR_NOMEM, "out of memory adding a force");
        p->cap = cap;
    }
    p->force_vertex[p->nforces] = vertex;
    v3_copy(f, p->force + 3 * p->nforces);
    ++p->nforces;
    return CS_OK;
}

cs_status cs_rod_problem_set_gravity(cs_rod_problem *p, const double g[3], cs_error *err)
{
    if (!cs_all_finite(g, 3)) return cs_error_set(err, CS_ERR_INVALID, "gravity contains NaN or Inf");
    v3_copy(g, p->gravity);
    return CS_OK;
}

const bool *cs_rod_problem_fixed(const cs_rod_problem *p) { return p->fixed; }

/* Adds the load gradient -f (constant) into g, or returns the load potential when g is NULL. */
static double loads(const cs_rod_problem *p, const double *x, double *g)
{
    double e = 0;
    for (int64_t k = 0; k < p->nforces; ++k) {
        const double *f = p->force + 3 * k;
        int64_t v = p->force_vertex[k];
        if (g) v3_axpy(g + 3 * v, -1, f, g + 3 * v);
        else e -= v3_dot(f, x + 3 * v);
    }
    if (p->gravity[0] != 0 || p->gravity[1] != 0 || p->gravity[2] != 0)
        for (int64_t v = 0; v < p->rod->nv; ++v) {
            double m = csi_rod_vertex_mass(p->rod, v, false);
            if (g) v3_axpy(g + 3 * v, -m, p->gravity, g + 3 * v);
            else e -= m * v3_dot(p->gravity, x + 3 * v);
        }
    return e;
}

double cs_rod_problem_load_energy(const cs_rod_problem *p, const double *x) { return loads(p, x, NULL); }

static cs_status model_energy(void *ctx, const double *x, double *energy, cs_error *err)
{
    (void)err;
    cs_rod_problem *p = ctx;
    *energy = cs_rod_energy(p->rod, x, NULL) + loads(p, x, NULL);
    return CS_OK;
}

static cs_status model_gradient(void *ctx, const double *x, double *g, cs_error *err)
{
    (void)err;
    cs_rod_problem *p = ctx;
    memset(g, 0, sizeof(double) * (size_t)cs_rod_nvars(p->rod));
    cs_rod_gradient_add(p->rod, x, g);
    loads(p, x, g);
    return CS_OK;
}

static cs_status model_hessian(void *ctx, const double *x, cs_sparse *h, cs_error *err)
{
    (void)err;
    cs_rod_problem *p = ctx;
    cs_rod_hessian_add(p->rod, x, NULL, h);
    return CS_OK;
}

static cs_sparse *model_pattern(void *ctx, cs_error *err)
{
    cs_rod_problem *p = ctx;
    return cs_rod_hessian_pattern(p->rod, err);
}

static cs_status model_accept(void *ctx, double *x, cs_error *err)
{
    cs_rod_problem *p = ctx;
    return cs_rod_update_frames(p->rod, x, err);
}

cs_model cs_rod_problem_model(cs_rod_problem *p)
{
    cs_model m;
    memset(&m, 0, sizeof m);
    m.ctx = p;
    m.nvars = cs_rod_nvars(p->rod);
    m.energy = model_energy;
    m.gradient = model_gradient;
    m.hessian = model_hessian;
    m.hessian_pattern = model_pattern;
    m.accept = model_accept;
    return m;
}

void cs_rod_problem_reactions(const cs_rod_problem *p, const double *x, double *r)
{
    int64_t n = cs_rod_nvars(p->rod);
    model_gradient((void *)p, x, r, NULL);
    /* At equilibrium a support supplies what the free body does not balance: R = ∂Π/∂x. */
    for (int64_t k = 0; k < n; ++k) r[k] = p->fixed[k] ? r[k] : 0.0;
}
