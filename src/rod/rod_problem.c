/* A single rod with supports and loads, exposed as a cs_model (see include/cshell/rod.h).
 * Supports are fixed variables (their values come from the state handed to the solver);
 * forces and gravity are linear potentials (energy and gradient only), couples add their
 * Hessian on the edge blocks of the rod's pattern.
 *
 * A couple M at a vertex acts on the vertex's edges (half on each of two, all on the end edge of an
 * open rod). On edge j, with t̄ its rest tangent, M splits into M∥ = (M·t̄) t̄ and M⊥ = M − M∥; the
 * potential of that share w M is
 *   V = −w (|M⊥| φ + (M·t̄) θ^j),   φ = atan2(q·e, p·e),  p = t̄, q = M⊥/|M⊥| × t̄,
 * φ the angle by which the edge vector e has turned about the fixed axis M⊥ from t̄ (measured in
 * the plane normal to the axis) and θ^j the edge's material angle. For a rotation about a fixed axis
 * (plane bending about M⊥, torsion about t̄) dV = −M·ω dt exactly: the work of the couple through the
 * frame rotation ω. In general 3D motion this "axial" couple is conservative by construction (a
 * dead couple is not: Argyris, "An excursion into large rotations", CMAME 32, 1982), and it is
 * singular only when e lies along the axis. φ is unwrapped continuously (nearest 2π branch to its
 * last accepted value), so an edge can turn by more than a half turn. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/rod.h"
#include "geom/vec3.h"
#include "rod/axial_couple.h"
#include "rod/rod_internal.h"

struct cs_rod_problem {
    cs_rod *rod;
    bool *fixed;           /* nvars */
    double gravity[3];     /* m/s² */
    double load_factor;    /* multiplies every load (cs_rod_problem_set_load_factor) */
    int64_t nforces, cap;  /* point forces */
    int64_t *force_vertex; /* nforces */
    double *force;         /* 3 nforces */
    int64_t nterms, tcap;  /* couple shares on edges (header note) */
    struct couple_term *terms;
};

/* The share of a couple on one edge (header note; c.phi: the last accepted φ). */
typedef struct couple_term {
    int64_t edge;
    csi_axial_couple c;
} couple_term;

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
    p->load_factor = 1;
    return p;
}

void cs_rod_problem_destroy(cs_rod_problem **p)
{
    if (!p || !*p) return;
    cs_free((*p)->fixed), cs_free((*p)->force_vertex), cs_free((*p)->force), cs_free((*p)->terms);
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
    if (p->rod->closed) return cs_error_set(err, CS_ERR_INVALID, "a closed rod has no ends to clamp");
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

/* Append the share w m of a couple on edge j. */
static cs_status add_couple_term(cs_rod_problem *p, int64_t j, double w, const double m[3], cs_error *err)
{
    if (p->nterms == p->tcap) {
        int64_t cap = p->tcap ? 2 * p->tcap : 8;
        couple_term *t = cs_realloc(p->terms, sizeof *t * (size_t)cap);
        if (!t) return cs_error_set(err, CS_ERR_NOMEM, "out of memory adding a couple");
        p->terms = t, p->tcap = cap;
    }
    couple_term *t = &p->terms[p->nterms++];
    t->edge = j;
    csi_axial_couple_init(&t->c, w, m, p->rod->rest_t + 3 * j);
    return CS_OK;
}

cs_status cs_rod_problem_add_couple(cs_rod_problem *p, int64_t vertex, const double m[3], cs_error *err)
{
    if (check_vertex(p, vertex, err) != CS_OK) return err ? err->status : CS_ERR_INVALID;
    if (!cs_all_finite(m, 3)) return cs_error_set(err, CS_ERR_INVALID, "couple contains NaN or Inf");
    const cs_rod *r = p->rod;
    int64_t before = vertex > 0 ? vertex - 1 : (r->closed ? r->ne - 1 : -1), after = vertex < r->ne ? vertex : -1;
    double w = before >= 0 && after >= 0 ? 0.5 : 1.0;
    cs_status st = CS_OK;
    if (before >= 0) st = add_couple_term(p, before, w, m, err);
    if (st == CS_OK && after >= 0) st = add_couple_term(p, after, w, m, err);
    return st;
}

cs_status cs_rod_problem_set_gravity(cs_rod_problem *p, const double g[3], cs_error *err)
{
    if (!cs_all_finite(g, 3)) return cs_error_set(err, CS_ERR_INVALID, "gravity contains NaN or Inf");
    v3_copy(g, p->gravity);
    return CS_OK;
}

cs_status cs_rod_problem_set_load_factor(cs_rod_problem *p, double factor, cs_error *err)
{
    if (!isfinite(factor)) return cs_error_set(err, CS_ERR_INVALID, "load factor %g is not finite", factor);
    p->load_factor = factor;
    return CS_OK;
}

const bool *cs_rod_problem_fixed(const cs_rod_problem *p) { return p->fixed; }

/* φ of a couple share at x, unwrapped near its last accepted value; its plane coordinates X, Y. */
static double couple_angle(const cs_rod *r, const couple_term *t, const double *x, double *X, double *Y)
{
    double e[3];
    v3_sub(x + 3 * csi_rod_edge_head(r, t->edge), x + 3 * t->edge, e);
    return csi_axial_couple_angle(&t->c, e, X, Y);
}

/* Potential of the couples (g NULL), or their gradient added into g (header note). */
static double couples(const cs_rod_problem *p, const double *x, double *g)
{
    const cs_rod *r = p->rod;
    double e = 0;
    for (int64_t k = 0; k < p->nterms; ++k) {
        const couple_term *t = &p->terms[k];
        int64_t th = cs_rod_theta_index(r, t->edge), h = csi_rod_edge_head(r, t->edge);
        double X = 0, Y = 0, phi = t->c.mperp != 0 ? couple_angle(r, t, x, &X, &Y) : 0, r2 = X * X + Y * Y;
        if (!g) {
            if (t->c.mperp != 0 && !(r2 > 0)) return INFINITY; /* the edge along the couple's axis */
            e -= p->load_factor * (t->c.mperp * phi + t->c.mpar * x[th]);
            continue;
        }
        g[th] -= p->load_factor * t->c.mpar;
        if (t->c.mperp == 0) continue;
        double ge[3];
        csi_axial_couple_gradient(&t->c, X, Y, ge);
        for (int c = 0; c < 3; ++c) {
            double d = -p->load_factor * ge[c];
            g[3 * t->edge + c] -= d, g[3 * h + c] += d;
        }
    }
    return e;
}

/* H += the couples' Hessian: −∂²(w|M⊥| φ)/∂e² on each edge block. */
static void couples_hessian(const cs_rod_problem *p, const double *x, cs_sparse *h)
{
    const cs_rod *r = p->rod;
    for (int64_t k = 0; k < p->nterms; ++k) {
        const couple_term *t = &p->terms[k];
        double X = 0, Y = 0, H[9], blk[36];
        if (t->c.mperp == 0) continue;
        couple_angle(r, t, x, &X, &Y);
        csi_axial_couple_hessian(&t->c, X, Y, H);
        int64_t idx[6], hd = csi_rod_edge_head(r, t->edge);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                double v = -p->load_factor * H[3 * i + j];
                blk[6 * i + j] = blk[6 * (3 + i) + 3 + j] = v;
                blk[6 * i + 3 + j] = blk[6 * (3 + i) + j] = -v;
            }
        for (int c = 0; c < 3; ++c) idx[c] = 3 * t->edge + c, idx[3 + c] = 3 * hd + c;
        cs_sparse_add_block(h, 6, idx, blk);
    }
}

/* Adds the load gradient into g, or returns the load potential when g is NULL. */
static double loads(const cs_rod_problem *p, const double *x, double *g)
{
    double e = couples(p, x, g);
    for (int64_t k = 0; k < p->nforces; ++k) {
        const double *f = p->force + 3 * k;
        int64_t v = p->force_vertex[k];
        if (g) v3_axpy(g + 3 * v, -p->load_factor, f, g + 3 * v);
        else e -= p->load_factor * v3_dot(f, x + 3 * v);
    }
    if (p->gravity[0] != 0 || p->gravity[1] != 0 || p->gravity[2] != 0)
        for (int64_t v = 0; v < p->rod->nv; ++v) {
            double m = p->load_factor * csi_rod_vertex_mass(p->rod, v, false);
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
    couples_hessian(p, x, h);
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
    cs_status st = cs_rod_update_frames(p->rod, x, err);
    for (int64_t k = 0; k < p->nterms && st == CS_OK; ++k) {
        double X, Y;
        if (p->terms[k].c.mperp != 0) p->terms[k].c.phi = couple_angle(p->rod, &p->terms[k], x, &X, &Y);
    }
    return st;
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
