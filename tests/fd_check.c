/* Finite-difference checks of a cs_model's derivatives (see fd_check.h). */
#include "fd_check.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/sparse.h"
#include "linkage/linkage_internal.h"
#include "rod/rod_internal.h"
#include "test_util.h"

cs_test_fd_def cs_test_fd_def_default(void)
{
    return (cs_test_fd_def){.mask = NULL,
                            .ndirections = 0,
                            .seed = 0x5DEECE66DULL,
                            .h_gradient = 1e-6,
                            .h_jacobian = 1e-6,
                            .h_energy2 = 1e-4,
                            .floor = 1e-8,
                            .tol_gradient = 1e-8,
                            .tol_jacobian = 1e-8,
                            .tol_energy2 = 1e-6,
                            .tol_outside = 1e-6,
                            .chart_ctx = NULL,
                            .save = NULL,
                            .restore = NULL};
}

/* Everything one check needs: the model, the accepted point, the directions (n x k, column j at
 * V + j n) and scratch. */
typedef struct fd_run {
    const cs_model *m;
    const cs_test_fd_def *def;
    int64_t n, k;
    const double *x;
    double *V, *y;
    int64_t *coord; /* coordinate mode: the variable of each direction; NULL for random ones */
} fd_run;

static double energy_at(const fd_run *r, const double *y)
{
    double e = 0;
    cs_error err;
    cs_error_clear(&err);
    if (r->m->energy(r->m->ctx, y, &e, &err) != CS_OK) fail_msg("fd check: energy failed: %s", err.message);
    return e;
}

static void gradient_at(const fd_run *r, const double *y, double *g)
{
    cs_error err;
    cs_error_clear(&err);
    if (r->m->gradient(r->m->ctx, y, g, &err) != CS_OK) fail_msg("fd check: gradient failed: %s", err.message);
}

static double dot(const double *a, const double *b, int64_t n)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += a[i] * b[i];
    return s;
}

/* r->y = x + a v_i + b v_j (j < 0: no second direction). */
static void displaced(const fd_run *r, int64_t i, double a, int64_t j, double b)
{
    for (int64_t c = 0; c < r->n; ++c) r->y[c] = r->x[c] + a * r->V[i * r->n + c] + (j >= 0 ? b * r->V[j * r->n + c] : 0.0);
}

/* The directions of def: coordinate columns of the mask, or random vectors on it. */
static int64_t make_directions(fd_run *r)
{
    const bool *mask = r->def->mask;
    int64_t nm = 0;
    for (int64_t c = 0; c < r->n; ++c) nm += !mask || mask[c];
    int64_t k = r->def->ndirections > 0 ? r->def->ndirections : nm;
    r->V = cs_calloc((size_t)(k * r->n), sizeof(double));
    if (!r->V) fail_msg("fd check: out of memory");
    if (r->def->ndirections > 0) {
        cs_test_rng rng = {r->def->seed ? r->def->seed : 1};
        for (int64_t j = 0; j < k; ++j) {
            double *v = r->V + j * r->n;
            for (int64_t c = 0; c < r->n; ++c)
                if (!mask || mask[c]) v[c] = cs_test_uniform(&rng, -1, 1);
            double len = sqrt(dot(v, v, r->n));
            for (int64_t c = 0; c < r->n && len > 0; ++c) v[c] /= len; /* steps h are lengths */
        }
        return k;
    }
    r->coord = cs_malloc(sizeof(int64_t) * (size_t)(k > 0 ? k : 1));
    if (!r->coord) fail_msg("fd check: out of memory");
    int64_t j = 0;
    for (int64_t c = 0; c < r->n; ++c)
        if (!mask || mask[c]) r->coord[j] = c, r->V[j * r->n + c] = 1.0, ++j;
    return k;
}

/* g·v_k against central differences of the energy. */
static double gradient_error(const fd_run *r, const double *g)
{
    double h = r->def->h_gradient, *an = cs_malloc(sizeof(double) * (size_t)r->k), *fd = cs_malloc(sizeof(double) * (size_t)r->k);
    for (int64_t j = 0; j < r->k; ++j) {
        an[j] = dot(g, r->V + j * r->n, r->n);
        displaced(r, j, h, -1, 0);
        double ep = energy_at(r, r->y);
        displaced(r, j, -h, -1, 0);
        fd[j] = (ep - energy_at(r, r->y)) / (2 * h);
    }
    double e = cs_test_rel_err(an, fd, (size_t)r->k, r->def->floor);
    cs_free(an), cs_free(fd);
    return e;
}

/* Gradient at the accepted point y (its chart saved before and restored after). */
static void accepted_gradient(const fd_run *r, double *g)
{
    const cs_test_fd_def *d = r->def;
    if (r->m->accept) {
        cs_error err;
        cs_error_clear(&err);
        d->save(d->chart_ctx);
        if (r->m->accept(r->m->ctx, r->y, &err) != CS_OK) fail_msg("fd check: accept failed: %s", err.message);
    }
    gradient_at(r, r->y, g);
    if (r->m->accept) d->restore(d->chart_ctx);
}

/* Q = Vᵀ H V against the symmetrized Vᵀ D of gradient differences at accepted points. */
static double jacobian_error(const fd_run *r, const double *Q)
{
    int64_t n = r->n, k = r->k;
    double h = r->def->h_jacobian;
    double *gp = cs_malloc(sizeof(double) * (size_t)n), *gm = cs_malloc(sizeof(double) * (size_t)n);
    double *P = cs_malloc(sizeof(double) * (size_t)(k * k));
    for (int64_t j = 0; j < k; ++j) {
        displaced(r, j, h, -1, 0);
        accepted_gradient(r, gp);
        displaced(r, j, -h, -1, 0);
        accepted_gradient(r, gm);
        for (int64_t c = 0; c < n; ++c) gp[c] = (gp[c] - gm[c]) / (2 * h);
        for (int64_t i = 0; i < k; ++i) P[i * k + j] = r->coord ? gp[r->coord[i]] : dot(r->V + i * n, gp, n);
    }
    for (int64_t i = 0; i < k; ++i)
        for (int64_t j = 0; j < i; ++j) P[i * k + j] = P[j * k + i] = 0.5 * (P[i * k + j] + P[j * k + i]);
    double e = cs_test_rel_err(Q, P, (size_t)(k * k), r->def->floor);
    cs_free(gp), cs_free(gm), cs_free(P);
    return e;
}

/* Q against energy second differences with the chart of x; in coordinate mode *outside gets the
 * largest difference outside the pattern relative to the largest one. */
static double energy2_error(const fd_run *r, const double *Q, const cs_sparse *hp, double *outside)
{
    int64_t k = r->k;
    double h = r->def->h_energy2, *F = cs_malloc(sizeof(double) * (size_t)(k * k)), out = 0, scale = 0;
    for (int64_t i = 0; i < k; ++i)
        for (int64_t j = i; j < k; ++j) {
            double e[4];
            for (int q = 0; q < 4; ++q) {
                displaced(r, i, q < 2 ? h : -h, j, q % 2 == 0 ? h : -h);
                e[q] = energy_at(r, r->y);
            }
            double v = (e[0] - e[1] - e[2] + e[3]) / (4 * h * h);
            F[i * k + j] = F[j * k + i] = v;
            scale = fmax(scale, fabs(v));
            if (r->coord && cs_sparse_find(hp, r->coord[i], r->coord[j]) < 0) out = fmax(out, fabs(v));
        }
    *outside = r->coord ? (scale > 0 ? out / scale : 0.0) : -1.0;
    double err = cs_test_rel_err(Q, F, (size_t)(k * k), r->def->floor);
    cs_free(F);
    return err;
}

cs_test_fd_report cs_test_fd_check(const cs_model *m, double *x, const cs_test_fd_def *def)
{
    cs_test_fd_report rep = {0, -1, -1, -1, -1, true};
    cs_error err;
    cs_error_clear(&err);
    if (m->accept && m->accept(m->ctx, x, &err) != CS_OK) fail_msg("fd check: accept failed: %s", err.message);
    if (m->accept && def->tol_jacobian > 0 && (!def->save || !def->restore))
        fail_msg("fd check: the Jacobian check of a model with accept needs the chart's save and restore");
    fd_run r = {m, def, m->nvars, 0, x, NULL, NULL, NULL};
    r.y = cs_malloc(sizeof(double) * (size_t)r.n);
    double *g = cs_calloc((size_t)r.n, sizeof(double));
    if (!r.y || !g) fail_msg("fd check: out of memory");
    r.k = rep.ndirections = make_directions(&r);
    gradient_at(&r, x, g);
    rep.gradient = gradient_error(&r, g);
    rep.pass = rep.gradient <= def->tol_gradient;
    if (def->tol_jacobian > 0 || def->tol_energy2 > 0) {
        cs_sparse *h = m->hessian_pattern(m->ctx, &err);
        if (!h) fail_msg("fd check: hessian_pattern failed: %s", err.message);
        cs_sparse_zero(h);
        if (m->hessian(m->ctx, x, h, &err) != CS_OK) fail_msg("fd check: hessian failed: %s", err.message);
        int64_t n = r.n, k = r.k;
        double *HV = cs_malloc(sizeof(double) * (size_t)(n * k)), *Q = cs_malloc(sizeof(double) * (size_t)(k * k));
        if (!HV || !Q) fail_msg("fd check: out of memory");
        for (int64_t j = 0; j < k; ++j) cs_sparse_matvec(h, r.V + j * n, HV + j * n);
        for (int64_t i = 0; i < k; ++i)
            for (int64_t j = 0; j < k; ++j) Q[i * k + j] = r.coord ? HV[j * n + r.coord[i]] : dot(r.V + i * n, HV + j * n, n);
        if (def->tol_jacobian > 0) {
            rep.jacobian = jacobian_error(&r, Q);
            rep.pass = rep.pass && rep.jacobian <= def->tol_jacobian;
        }
        if (def->tol_energy2 > 0) {
            rep.energy2 = energy2_error(&r, Q, h, &rep.outside);
            rep.pass = rep.pass && rep.energy2 <= def->tol_energy2 && rep.outside <= def->tol_outside;
        }
        cs_free(HV), cs_free(Q);
        cs_sparse_destroy(&h);
    }
    cs_free(r.V), cs_free(r.y), cs_free(r.coord), cs_free(g);
    return rep;
}

void cs_test_fd_expect_linkage(cs_linkage *lk, double *q, cs_test_fd_def *def, uint64_t seed, const char *label)
{
    for (int dirs = 0; dirs <= 8; dirs += 8) { /* columns, then random directions */
        def->ndirections = dirs, def->seed = seed;
        cs_test_fd_report r = cs_test_fd_check_linkage(lk, q, def);
        cs_test_fd_expect(label, &r, def);
    }
}

void cs_test_fd_expect(const char *label, const cs_test_fd_report *r, const cs_test_fd_def *def)
{
    char text[160];
    const char *dirs = def->ndirections > 0 ? "random directions" : "columns";
    snprintf(text, sizeof text, "%s: gradient vs central diff. (%lld %s)", label, (long long)r->ndirections, dirs);
    CS_CHECK_REL(text, r->gradient, def->tol_gradient);
    if (r->jacobian >= 0) {
        snprintf(text, sizeof text, "%s: Hessian vs sym. gradient Jacobian", label);
        CS_CHECK_REL(text, r->jacobian, def->tol_jacobian);
    }
    if (r->energy2 >= 0) {
        snprintf(text, sizeof text, "%s: Hessian vs energy 2nd diff.", label);
        CS_CHECK_REL(text, r->energy2, def->tol_energy2);
    }
    if (r->outside >= 0) {
        snprintf(text, sizeof text, "%s: energy 2nd diff. outside the pattern", label);
        CS_CHECK_REL(text, r->outside, def->tol_outside);
    }
}

/* ---------------------------------------------------------------------------------- */
/* The library's models */

/* The frames of a rod (its chart): saved before accepting a perturbed point, restored after. */
typedef struct rod_chart {
    cs_rod *rod;
    double *src_t, *src_a, *ref_twist;
} rod_chart;

static void rod_chart_copy(cs_rod *r, double *t, double *a, double *tw, bool to_rod)
{
    size_t n3 = sizeof(double) * 3 * (size_t)r->ne, ni = sizeof(double) * (size_t)r->ni;
    memcpy(to_rod ? r->src_t : t, to_rod ? t : r->src_t, n3);
    memcpy(to_rod ? r->src_a : a, to_rod ? a : r->src_a, n3);
    memcpy(to_rod ? r->ref_twist : tw, to_rod ? tw : r->ref_twist, ni);
}

static void rod_chart_save(void *ctx)
{
    rod_chart *c = ctx;
    rod_chart_copy(c->rod, c->src_t, c->src_a, c->ref_twist, false);
}

static void rod_chart_restore(void *ctx)
{
    rod_chart *c = ctx;
    rod_chart_copy(c->rod, c->src_t, c->src_a, c->ref_twist, true);
}

/* Gradient and Hessian of the rod (through its rod problem's model, no supports or loads)
 * against central differences: the energy with the frames of x, and the gradients at
 * perturbed points with the frames re-based (time-parallel update) there as Newton does. */
cs_test_fd_report cs_test_fd_check_rod(cs_rod *rod, double *x, const cs_test_fd_def *base)
{
    cs_rod_problem *p = cs_rod_problem_create(rod, NULL);
    assert_non_null(p);
    cs_test_fd_report r = cs_test_fd_check_rod_problem(p, x, base);
    cs_rod_problem_destroy(&p);
    return r;
}

/* The same with the problem's loads (its supports are ignored: every direction of def is checked). */
cs_test_fd_report cs_test_fd_check_rod_problem(cs_rod_problem *p, double *x, const cs_test_fd_def *base)
{
    cs_rod *rod = cs_rod_problem_rod(p);
    size_t ne = (size_t)cs_rod_nedges(rod);
    rod_chart c = {rod, cs_malloc(sizeof(double) * 3 * ne), cs_malloc(sizeof(double) * 3 * ne),
                   cs_malloc(sizeof(double) * (ne + 1))};
    cs_test_fd_def d = *base;
    d.chart_ctx = &c, d.save = rod_chart_save, d.restore = rod_chart_restore;
    cs_model m = cs_rod_problem_model(p);
    cs_test_fd_report r = cs_test_fd_check(&m, x, &d);
    cs_free(c.src_t), cs_free(c.src_a), cs_free(c.ref_twist);
    return r;
}

/* The chart of a linkage (joint frames, segment frames, accepted state): a snapshot. */
typedef struct linkage_chart {
    cs_linkage *lk;
    double *snap, *q;
} linkage_chart;

static void linkage_chart_save(void *ctx)
{
    linkage_chart *c = ctx;
    csi_lk_snapshot_save(c->lk, c->snap);
}

static void linkage_chart_restore(void *ctx)
{
    linkage_chart *c = ctx;
    csi_lk_snapshot_restore(c->lk, c->snap, c->q);
}

/* Gradient and Hessian of the linkage model at the accepted q against central differences: the
 * energy with the frames of q, the gradients at accepted perturbed points (rotations folded,
 * frames transported there). */
cs_test_fd_report cs_test_fd_check_linkage(cs_linkage *lk, double *q, const cs_test_fd_def *base)
{
    linkage_chart c = {lk, cs_malloc(sizeof(double) * (size_t)csi_lk_snapshot_size(lk)),
                       cs_malloc(sizeof(double) * (size_t)cs_linkage_nvars(lk))};
    cs_test_fd_def d = *base;
    d.chart_ctx = &c, d.save = linkage_chart_save, d.restore = linkage_chart_restore;
    cs_model m = cs_linkage_model(lk);
    cs_test_fd_report r = cs_test_fd_check(&m, q, &d);
    cs_free(c.snap), cs_free(c.q);
    return r;
}
