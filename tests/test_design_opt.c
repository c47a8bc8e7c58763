/* The design optimization problem (cshell/design_opt.h): the objective's adjoint gradient with
 * respect to the design variables and the deployed angle against central differences of full
 * equilibrium solves (each from the same warm start), the first-order warm start, failed trials
 * (reported, the last good state kept), and the regularizers of cshell/design_terms.h as design
 * terms, and the smoothed maximum stress's adjoint gradient against central differences of full
 * equilibrium solves. Design: a 4 x 4 grid of curved beams. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/design.h"
#include "cshell/design_opt.h"
#include "cshell/design_terms.h"
#include "cshell/linkage.h"
#include "cshell/section.h"

enum { NA = 4 };

typedef struct fixture {
    cs_design *d;
    double *q;
    cs_linkage *lk;
    int64_t nodes[2 * NA * NA];
    cs_design_curve curves[2 * NA];
    double *target; /* 3 nj target joint positions */
    int64_t nj;
} fixture;

/* F = ½ Σ_j w ‖x_j − x̂_j‖², w = 1/nj (weights summing to one): a joint-position target. */
static cs_status position_target(void *ctx, const double *x, double *e, double *g, double *h, cs_error *err)
{
    (void)err;
    const fixture *f = ctx;
    double w = 1.0 / (double)f->nj;
    *e = 0;
    for (int64_t i = 0; i < 3 * f->nj; ++i) {
        double d = x[i] - f->target[i];
        *e += 0.5 * w * d * d;
        if (g) g[i] += w * d;
    }
    for (int64_t j = 0; h && j < f->nj; ++j)
        for (int a = 0; a < 9; ++a) h[9 * j + a] = a % 4 == 0 ? w : 0.0;
    return CS_OK;
}

/* The fixture with every joint's stacking offsets ±offset (m), joint pin pinned when pin >= 0. */
static void build_stacked(fixture *f, uint64_t seed, double offset, int64_t pin)
{
    memset(f, 0, sizeof *f);
    cs_test_rng rng = {seed};
    for (int fam = 0; fam < 2; ++fam)
        for (int r = 0; r < NA; ++r) {
            int64_t *nd = f->nodes + NA * (NA * fam + r);
            for (int t = 0; t < NA; ++t) nd[t] = fam == 0 ? (int64_t)r * NA + t : (int64_t)t * NA + r;
            f->curves[NA * fam + r] = (cs_design_curve){NA, nd, false};
        }
    cs_design_def def = cs_design_def_default();
    def.nnodes = NA * NA, def.ncurves = 2 * NA, def.curves = f->curves, def.control_points = 1;
    def.edges_per_segment = 6;
    f->d = cs_design_create(&def, NULL);
    assert_non_null(f->d);
    int64_t nq = cs_design_nvars(f->d);
    f->q = cs_calloc((size_t)nq, sizeof(double));
    for (int i = 0; i < NA; ++i)
        for (int j = 0; j < NA; ++j) {
            f->q[2 * (NA * i + j)] = 0.1 * j + cs_test_uniform(&rng, -0.01, 0.01);
            f->q[2 * (NA * i + j) + 1] = 0.1 * i + cs_test_uniform(&rng, -0.01, 0.01);
        }
    for (int64_t k = 2 * NA * NA; k < nq; ++k) f->q[k] = cs_test_uniform(&rng, -0.008, 0.008);
    cs_rod_edge_props props = {2e9 * 2e-5, {2e9 * 6.7e-12, 0, 2e9 * 1.7e-10}, 8e8 * 2.5e-11, 0};
    cs_design_linkage dl;
    assert_int_equal(cs_design_to_linkage_def(f->d, f->q, &props, &dl, NULL), CS_OK);
    dl.def.average_angle = true;
    double *offsets = cs_malloc(sizeof(double) * 2 * (size_t)dl.def.njoints);
    for (int64_t j = 0; j < dl.def.njoints; ++j) offsets[2 * j] = offset, offsets[2 * j + 1] = -offset;
    if (offset > 0) dl.def.joint_offsets = offsets;
    dl.def.pin_joint = pin;
    cs_error err;
    f->lk = cs_linkage_create(&dl.def, &err);
    cs_free(offsets);
    if (!f->lk) fail_msg("%s", err.message);
    cs_design_linkage_free(&dl);
    f->nj = cs_linkage_njoints(f->lk);
    f->target = cs_malloc(sizeof(double) * 3 * (size_t)f->nj);
    /* A target near the deployed shape: the flat joints lifted into a shallow dome. */
    const double *q = cs_linkage_state(f->lk);
    for (int64_t j = 0; j < f->nj; ++j) {
        const double *p = q + cs_linkage_joint_var(f->lk, j);
        double dx = p[0] - 0.15, dy = p[1] - 0.15;
        f->target[3 * j] = p[0], f->target[3 * j + 1] = p[1], f->target[3 * j + 2] = 0.02 - 0.8 * (dx * dx + dy * dy);
    }
}

static void build(fixture *f, uint64_t seed) { build_stacked(f, seed, 0, -1); }

static void teardown(fixture *f)
{
    cs_linkage_destroy(&f->lk);
    cs_design_destroy(&f->d);
    cs_free(f->q), cs_free(f->target);
}

static cs_design_opt *make_problem_terms(fixture *f, int nterms, const cs_design_term *terms)
{
    cs_joint_potential target = {f, position_target};
    cs_design_opt_def def = cs_design_opt_def_default();
    def.deploy.steps = 6;
    def.deploy.perturbation = 1e-3;
    def.nterms = nterms, def.terms = terms;
    cs_error err;
    cs_design_opt *o = cs_design_opt_create(f->d, f->q, f->lk, 75 * CS_DEG, &target, &def, &err);
    if (!o) fail_msg("cs_design_opt_create: %s", err.message);
    return o;
}

static cs_design_opt *make_problem(fixture *f) { return make_problem_terms(f, 0, NULL); }

/* Move the target onto the deployed joints (a few evaluations at q): the fitting residual vanishes
 * and the Hessian-vector product becomes exact. */
static void target_on_deployed(cs_design_opt *o, fixture *f, const double *q, double alpha, double *g)
{
    double ga;
    cs_error err;
    for (int it = 0; it < 3; ++it) {
        assert_int_equal(cs_design_opt_evaluate(o, q, alpha, NULL, g, &ga, &err), CS_OK);
        cs_linkage *lk = cs_design_opt_linkage(o);
        for (int64_t j = 0; j < f->nj; ++j)
            memcpy(f->target + 3 * j, cs_linkage_state(lk) + cs_linkage_joint_var(lk, j), sizeof(double) * 3);
    }
}

static double objective(cs_design_opt *o, const double *q, double alpha)
{
    cs_design_opt_eval ev;
    cs_error err;
    cs_status st = cs_design_opt_evaluate(o, q, alpha, &ev, NULL, NULL, &err);
    if (st != CS_OK) fail_msg("evaluate: %s", err.message);
    return ev.objective;
}

static void design_opt_gradient_matches_finite_differences(void **state)
{
    (void)state;
    fixture f;
    build(&f, 7);
    cs_design_opt *o = make_problem(&f);
    int64_t nq = cs_design_opt_nvars(o);
    double *g = cs_malloc(sizeof(double) * (size_t)nq), *v = cs_malloc(sizeof(double) * (size_t)nq);
    double *qt = cs_malloc(sizeof(double) * (size_t)nq), ga, alpha = 75 * CS_DEG;
    cs_design_opt_eval ev;
    cs_error err;
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, &ev, g, &ga, &err), CS_OK);
    printf("    start: J %.6f (E/E0 %.4f, target %.4f), E0 %.4e J, l0 %.3f m\n", ev.objective, ev.energy_term,
           ev.target_term, cs_design_opt_energy0(o), cs_design_opt_length(o));
    assert_true(fabs(ev.energy_term - 1) < 1e-8);
    cs_test_rng rng = {99};
    double worst = 0;
    for (int trial = 0; trial < 4; ++trial) {
        /* Directions scaled like the variables: positions and offsets in millimetres. */
        for (int64_t k = 0; k < nq; ++k) v[k] = 1e-3 * cs_test_uniform(&rng, -1, 1);
        double h = 1e-4, gv = 0, jp, jm;
        for (int64_t k = 0; k < nq; ++k) qt[k] = f.q[k] + h * v[k], gv += g[k] * v[k];
        jp = objective(o, qt, alpha);
        for (int64_t k = 0; k < nq; ++k) qt[k] = f.q[k] - h * v[k];
        jm = objective(o, qt, alpha);
        double fd = (jp - jm) / (2 * h), e = fabs(fd - gv) / fabs(gv);
        printf("    direction %d: dJ.v %.9e, central difference %.9e\n", trial, gv, fd);
        worst = fmax(worst, e);
    }
    CS_CHECK_REL("dJ/dq (adjoint) vs central differences", worst, 1e-7);
    double h = 1e-5, fd = (objective(o, f.q, alpha + h) - objective(o, f.q, alpha - h)) / (2 * h);
    CS_CHECK_REL("dJ/dalpha (adjoint) vs central differences", fabs(fd - ga) / fabs(ga), 1e-9);
    cs_free(g), cs_free(v), cs_free(qt);
    cs_design_opt_destroy(&o);
    teardown(&f);
}

/* The first-order prediction makes a nearby design's solve cheap; a design whose rest map fails is
 * an error and leaves the last state; the same design again gives the same objective. */
static void design_opt_warm_start_and_failures(void **state)
{
    (void)state;
    fixture f;
    build(&f, 11);
    cs_design_opt *o = make_problem(&f);
    int64_t nq = cs_design_opt_nvars(o);
    double *qt = cs_malloc(sizeof(double) * (size_t)nq), alpha = 75 * CS_DEG;
    cs_design_opt_eval ev;
    cs_error err;
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, &ev, NULL, NULL, &err), CS_OK);
    double j0 = ev.objective;
    memcpy(qt, f.q, sizeof(double) * (size_t)nq);
    for (int64_t k = 2 * NA * NA; k < nq; ++k) qt[k] *= 1.05;
    assert_int_equal(cs_design_opt_evaluate(o, qt, alpha + 0.01, &ev, NULL, NULL, &err), CS_OK);
    printf("    nearby design: %d Newton iterations (predicted %d)\n", ev.newton_iterations, ev.predicted);
    assert_true(ev.predicted && ev.newton_iterations <= 4);
    /* Two nodes of a curve on top of each other: the rest map refuses the design. */
    memcpy(qt, f.q, sizeof(double) * (size_t)nq);
    qt[2] = qt[0], qt[3] = qt[1];
    assert_int_equal(cs_design_opt_evaluate(o, qt, alpha, &ev, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    degenerate design: %s\n", err.message);
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, &ev, NULL, NULL, &err), CS_OK);
    CS_CHECK_REL("objective of the start design again", fabs(ev.objective - j0) / j0, 1e-9);
    cs_free(qt);
    cs_design_opt_destroy(&o);
    teardown(&f);
}

/* Stacked beams (offsets 12 mm at every joint, segments about 100 mm): a design that brings two joints
 * of a segment closer than twice the offset has no linkage (cs_linkage_create refuses it), so it
 * cannot be evaluated; the problem stays at its last good state. */
static void design_opt_refuses_segments_shorter_than_stacking(void **state)
{
    (void)state;
    fixture f;
    build_stacked(&f, 11, 0.012, -1);
    cs_design_opt *o = make_problem(&f);
    int64_t nq = cs_design_opt_nvars(o);
    double *qt = cs_malloc(sizeof(double) * (size_t)nq), alpha = 75 * CS_DEG;
    cs_design_opt_eval ev;
    cs_error err;
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, &ev, NULL, NULL, &err), CS_OK);
    double j0 = ev.objective;
    /* node 1 towards node 0 (the first segment of curve 0): chord 25 mm, then 23 mm (limit 24 mm) */
    for (int k = 0; k < 2; ++k) {
        memcpy(qt, f.q, sizeof(double) * (size_t)nq);
        double dx = f.q[2] - f.q[0], dy = f.q[3] - f.q[1], c = hypot(dx, dy), want = k == 0 ? 0.025 : 0.023;
        qt[2] = f.q[0] + dx * want / c, qt[3] = f.q[1] + dy * want / c;
        cs_status st = cs_design_opt_evaluate(o, qt, alpha, &ev, NULL, NULL, &err);
        printf("    chord %.0f mm: status %d\n", 1e3 * want, (int)st);
        assert_int_equal(st, k == 0 ? CS_OK : CS_NOT_CONVERGED);
    }
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, &ev, NULL, NULL, &err), CS_OK);
    CS_CHECK_REL("objective of the start design again", fabs(ev.objective - j0) / j0, 1e-6);
    cs_free(qt);
    cs_design_opt_destroy(&o);
    teardown(&f);
}

/* A pinned linkage deploys held by its pin, then is moved rigidly onto the target before the pin
 * gives way to the attraction. The target here is the free deployment turned by 20° about x and
 * shifted by 12 cm: the equilibrium must be exactly that (energy of the free deployment, no residual). */
static void design_opt_pinned_start_aligns_with_target(void **state)
{
    (void)state;
    fixture f, g;
    build_stacked(&f, 11, 0, 4);
    build_stacked(&g, 11, 0, 4);
    cs_deploy_def dd = cs_deploy_def_default();
    dd.steps = 6, dd.perturbation = 1e-3, dd.target_angle = 75 * CS_DEG;
    double *x = cs_malloc(sizeof(double) * (size_t)cs_linkage_nvars(g.lk));
    memcpy(x, cs_linkage_state(g.lk), sizeof(double) * (size_t)cs_linkage_nvars(g.lk));
    cs_error err;
    if (cs_linkage_deploy(g.lk, x, &dd, NULL, &err) != CS_OK) fail_msg("deploy: %s", err.message);
    double e_free = cs_linkage_energy(g.lk, cs_linkage_state(g.lk), NULL), c[3] = {0, 0, 0};
    for (int64_t j = 0; j < f.nj; ++j)
        for (int k = 0; k < 3; ++k) c[k] += cs_linkage_state(g.lk)[cs_linkage_joint_var(g.lk, j) + k] / (double)f.nj;
    const double a = 20 * CS_DEG, shift[3] = {0.05, -0.03, 0.1};
    for (int64_t j = 0; j < f.nj; ++j) {
        const double *p = cs_linkage_state(g.lk) + cs_linkage_joint_var(g.lk, j);
        double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]}, *t = f.target + 3 * j;
        t[0] = c[0] + d[0] + shift[0];
        t[1] = c[1] + cos(a) * d[1] - sin(a) * d[2] + shift[1];
        t[2] = c[2] + sin(a) * d[1] + cos(a) * d[2] + shift[2];
    }
    cs_design_opt *o = make_problem(&f);
    cs_design_opt_eval ev;
    assert_int_equal(cs_design_opt_evaluate(o, f.q, 75 * CS_DEG, &ev, NULL, NULL, &err), CS_OK);
    printf("    free deployment %.9g J, attracted start %.9g J, target term %.3g, %d Newton iterations\n", e_free,
           cs_design_opt_energy0(o), ev.target_term, ev.newton_iterations);
    CS_CHECK_REL("start energy vs the free deployment", fabs(cs_design_opt_energy0(o) - e_free) / e_free, 1e-8);
    assert_true(ev.target_term < 1e-12);
    cs_free(x);
    cs_design_opt_destroy(&o);
    teardown(&f);
    teardown(&g);
}

/* With the target on the deployed joints (zero residual) the Hessian-vector product is exact: it must
 * match central differences of the adjoint gradient (each gradient a full equilibrium solve). */
static void design_opt_hvp_matches_finite_differences(void **state)
{
    (void)state;
    fixture f;
    build(&f, 5);
    cs_design_opt *o = make_problem(&f);
    int64_t nq = cs_design_opt_nvars(o);
    double *g = cs_malloc(sizeof(double) * (size_t)nq), *gm = cs_malloc(sizeof(double) * (size_t)nq);
    double *v = cs_malloc(sizeof(double) * (size_t)nq), *hv = cs_malloc(sizeof(double) * (size_t)nq);
    double *qt = cs_malloc(sizeof(double) * (size_t)nq), ga, gam, ha, alpha = 75 * CS_DEG;
    cs_error err;
    target_on_deployed(o, &f, f.q, alpha, g);
    cs_test_rng rng = {3};
    double worst = 0;
    for (int trial = 0; trial < 3; ++trial) {
        for (int64_t k = 0; k < nq; ++k) v[k] = 1e-3 * cs_test_uniform(&rng, -1, 1);
        double va = trial == 2 ? 0.01 : 0.0, h = 1e-3;
        assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, NULL, g, &ga, &err), CS_OK);
        assert_int_equal(cs_design_opt_hvp(o, v, va, hv, &ha, &err), CS_OK);
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < nq; ++k) qt[k] = f.q[k] + (side ? -h : h) * v[k];
            assert_int_equal(cs_design_opt_evaluate(o, qt, alpha + (side ? -h : h) * va, NULL, side ? gm : g,
                                                    side ? &gam : &ga, &err), CS_OK);
        }
        for (int64_t k = 0; k < nq; ++k) g[k] = (g[k] - gm[k]) / (2 * h);
        double num = (ga - gam) / (2 * h) - ha, den = 0, d = 0;
        for (int64_t k = 0; k < nq; ++k) d += (g[k] - hv[k]) * (g[k] - hv[k]), den += g[k] * g[k];
        double e = sqrt(d + num * num) / sqrt(den + ((ga - gam) / (2 * h)) * ((ga - gam) / (2 * h)));
        printf("    direction %d (v_alpha %g): |HVP - FD| / |FD| = %.3e\n", trial, va, e);
        worst = fmax(worst, e);
    }
    CS_CHECK_REL("Hessian-vector product vs central differences of the gradient", worst, 2e-6);
    cs_free(g), cs_free(gm), cs_free(v), cs_free(hv), cs_free(qt);
    cs_design_opt_destroy(&o);
    teardown(&f);
}

/* The fairness and rest-curvature regularizers (cshell/design_terms.h) as design terms: the
 * regularization the problem reports, and the gradient and Hessian-vector product of J with them
 * against central differences (target on the deployed joints, so the product is exact). */
static void design_opt_with_regularizers(void **state)
{
    (void)state;
    fixture f;
    build(&f, 13);
    int64_t nq = cs_design_nvars(f.d), n = cs_design_rest_nparams(f.d, cs_design_edges_per_segment(f.d));
    double *p = cs_malloc(sizeof(double) * (size_t)n), kappa0, rip, rk;
    assert_int_equal(cs_design_rest_params(f.d, f.q, n, p, NULL), CS_OK);
    assert_int_equal(cs_curvature_reg_scale(f.d, p, n, &kappa0, NULL), CS_OK);
    /* the reference is the regular grid, so the jittered start has a fairness residual */
    double *qref = cs_malloc(sizeof(double) * (size_t)nq);
    memcpy(qref, f.q, sizeof(double) * (size_t)nq);
    for (int i = 0; i < NA; ++i)
        for (int j = 0; j < NA; ++j) qref[2 * (NA * i + j)] = 0.1 * j, qref[2 * (NA * i + j) + 1] = 0.1 * i;
    cs_fairness_def fd = cs_fairness_def_default();
    fd.l0 = 0.3 * sqrt(2.0), fd.q_ref = qref;
    cs_fairness *fair = cs_fairness_create(f.d, &fd, NULL);
    assert_non_null(fair);
    cs_curvature_reg_term ct = {f.d, kappa0};
    assert_int_equal(cs_fairness_eval(fair, f.q, &rip, NULL, NULL), CS_OK);
    assert_int_equal(cs_curvature_reg_eval_q(f.d, f.q, kappa0, &rk, NULL, NULL), CS_OK);
    const double wip = 0.3 / rip, wk = 0.3 / rk; /* each term 0.3 at the start, E/E0 = 1 */
    cs_design_term terms[2] = {cs_fairness_design_term(fair, wip), cs_curvature_reg_design_term(&ct, wk)};
    cs_design_opt *o = make_problem_terms(&f, 2, terms);
    double *g = cs_malloc(sizeof(double) * (size_t)nq), *gm = cs_malloc(sizeof(double) * (size_t)nq);
    double *v = cs_malloc(sizeof(double) * (size_t)nq), *hv = cs_malloc(sizeof(double) * (size_t)nq);
    double *qt = cs_malloc(sizeof(double) * (size_t)nq), ga, gam, ha, alpha = 75 * CS_DEG;
    cs_design_opt_eval ev;
    cs_error err;
    target_on_deployed(o, &f, f.q, alpha, g);
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, &ev, g, &ga, &err), CS_OK);
    printf("    R_ip %.4e (w %.3g), R_kappa %.4e (w %.3g, kappa0 %.4f m): regularization %.6f of J %.6f\n", rip, wip,
           rk, wk, kappa0, ev.regularization, ev.objective);
    CS_CHECK_REL("regularization vs w_ip R_ip + w_k R_kappa", fabs(ev.regularization - 0.6) / 0.6, 1e-14);
    cs_test_rng rng = {8};
    double gworst = 0, hworst = 0;
    for (int trial = 0; trial < 2; ++trial) {
        for (int64_t k = 0; k < nq; ++k) v[k] = 1e-3 * cs_test_uniform(&rng, -1, 1);
        assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, NULL, g, &ga, &err), CS_OK);
        assert_int_equal(cs_design_opt_hvp(o, v, 0.0, hv, &ha, &err), CS_OK);
        double gv = 0, h = 1e-3, jpm[2];
        for (int64_t k = 0; k < nq; ++k) gv += g[k] * v[k];
        for (int side = 0; side < 2; ++side) {
            for (int64_t k = 0; k < nq; ++k) qt[k] = f.q[k] + (side ? -h : h) * v[k];
            assert_int_equal(cs_design_opt_evaluate(o, qt, alpha, &ev, side ? gm : g, side ? &gam : &ga, &err), CS_OK);
            jpm[side] = ev.objective;
        }
        gworst = fmax(gworst, fabs((jpm[0] - jpm[1]) / (2 * h) - gv) / fabs(gv));
        for (int64_t k = 0; k < nq; ++k) g[k] = (g[k] - gm[k]) / (2 * h);
        double e = cs_test_rel_err(hv, g, (size_t)nq, 1e-300);
        printf("    direction %d: |HVP - FD| / |FD| = %.3e\n", trial, e);
        hworst = fmax(hworst, e);
    }
    CS_CHECK_REL("dJ/dq with the regularizers vs central differences", gworst, 3e-8);
    CS_CHECK_REL("HVP with the regularizers vs central differences", hworst, 5e-7);
    cs_free(g), cs_free(gm), cs_free(v), cs_free(hv), cs_free(qt), cs_free(p), cs_free(qref);
    cs_design_opt_destroy(&o);
    cs_fairness_destroy(&fair);
    teardown(&f);
}

/* S = the p-norm of the deployed stress at (q, alpha), each a full equilibrium solve from the last one. */
static double stress_at(cs_design_opt *o, const cs_stress_material *mat, const double *q, double alpha)
{
    double S;
    cs_error err;
    objective(o, q, alpha);
    if (cs_design_opt_stress(o, mat, 8, &S, NULL, NULL, NULL, &err) != CS_OK) fail_msg("stress: %s", err.message);
    return S;
}

/* dS/dq and dS/dᾱ of the smoothed maximum stress (one back-solve) against central differences. The
 * section is the one of the fixture's stiffnesses: 2 mm (u) x 10 mm (v), E = 2 GPa, G = 0.8 GPa. */
static void design_opt_stress_gradient_matches_finite_differences(void **state)
{
    (void)state;
    fixture f;
    build(&f, 7);
    cs_design_opt *o = make_problem(&f);
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.002, sd.height = 0.01;
    cs_section *sec = cs_section_create(&sd, NULL);
    assert_non_null(sec);
    cs_linkage *lk = cs_design_opt_linkage(o);
    int64_t ns = cs_linkage_nsegments(lk), nq = cs_design_opt_nvars(o);
    cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)ns);
    for (int64_t s = 0; s < ns; ++s) mat[s] = (cs_stress_material){sec, 2e9, 8e8};
    double *g = cs_malloc(sizeof(double) * (size_t)nq), *v = cs_malloc(sizeof(double) * (size_t)nq);
    double *qt = cs_malloc(sizeof(double) * (size_t)nq), ga, S, smax, alpha = 75 * CS_DEG;
    cs_error err;
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, NULL, g, &ga, &err), CS_OK);
    assert_int_equal(cs_design_opt_stress(o, mat, 8, &S, &smax, g, &ga, &err), CS_OK);
    printf("    deployed: p-norm (p = 8) %.6e Pa, max %.6e Pa, dS/dalpha %.6e Pa/rad\n", S, smax, ga);
    assert_true(S >= smax && smax > 1e5);
    cs_test_rng rng = {31};
    double fds[3], gvs[3];
    for (int trial = 0; trial < 3; ++trial) {
        for (int64_t k = 0; k < nq; ++k) v[k] = 1e-3 * cs_test_uniform(&rng, -1, 1);
        double h = 1e-4, gv = 0, sp, sm;
        for (int64_t k = 0; k < nq; ++k) qt[k] = f.q[k] + h * v[k], gv += g[k] * v[k];
        sp = stress_at(o, mat, qt, alpha);
        for (int64_t k = 0; k < nq; ++k) qt[k] = f.q[k] - h * v[k];
        sm = stress_at(o, mat, qt, alpha);
        fds[trial] = (sp - sm) / (2 * h), gvs[trial] = gv;
        printf("    direction %d: dS.v %.9e, central difference %.9e\n", trial, gv, fds[trial]);
    }
    /* over the three directions together: one of them has a small dS.v, where the equilibria's own
     * tolerance (an absolute error of about 5e-3 in dS.v here) dominates */
    CS_CHECK_REL("dS/dq (adjoint) vs central differences", cs_test_rel_err(gvs, fds, 3, 0), 1e-7);
    double h = 1e-5, fd = (stress_at(o, mat, f.q, alpha + h) - stress_at(o, mat, f.q, alpha - h)) / (2 * h);
    CS_CHECK_REL("dS/dalpha (adjoint) vs central differences", fabs(fd - ga) / fabs(ga), 5e-8);
    /* the stress's adjoint leaves the objective's Hessian-vector product as it was */
    double *h1 = cs_malloc(sizeof(double) * (size_t)nq), *h2 = cs_malloc(sizeof(double) * (size_t)nq), ha1, ha2;
    for (int64_t k = 0; k < nq; ++k) v[k] = 1e-3 * cs_test_uniform(&rng, -1, 1);
    assert_int_equal(cs_design_opt_evaluate(o, f.q, alpha, NULL, g, &ga, &err), CS_OK);
    assert_int_equal(cs_design_opt_hvp(o, v, 0.01, h1, &ha1, &err), CS_OK);
    assert_int_equal(cs_design_opt_stress(o, mat, 8, &S, NULL, qt, &ga, &err), CS_OK);
    assert_int_equal(cs_design_opt_hvp(o, v, 0.01, h2, &ha2, &err), CS_OK);
    assert_true(ha1 == ha2 && memcmp(h1, h2, sizeof(double) * (size_t)nq) == 0);
    cs_free(h1), cs_free(h2);
    cs_free(g), cs_free(v), cs_free(qt), cs_free(mat);
    cs_section_destroy(&sec);
    cs_design_opt_destroy(&o);
    teardown(&f);
}

int test_design_opt_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_opt_gradient_matches_finite_differences),
        cmocka_unit_test(design_opt_warm_start_and_failures),
        cmocka_unit_test(design_opt_refuses_segments_shorter_than_stacking),
        cmocka_unit_test(design_opt_pinned_start_aligns_with_target),
        cmocka_unit_test(design_opt_hvp_matches_finite_differences),
        cmocka_unit_test(design_opt_with_regularizers),
        cmocka_unit_test(design_opt_stress_gradient_matches_finite_differences),
    };
    return cmocka_run_group_tests_name("design_opt", tests, NULL, NULL);
}
