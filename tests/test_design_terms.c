/* Tests of the design-optimization terms (src/optimize/, include/cshell/design_terms.h): the
 * fairness regularizer (graph, hand values, gradient and exact HVP against central differences),
 * the rest-curvature regularizer (its path graph across joints, p- and q-level derivatives, the
 * Gauss-Newton product), the flat opening angles against the flat linkage's own, their VJP, the
 * smooth minimum and the constraint, the von Mises p-norm, and invalid input. Designs: lattice
 * layouts of the library (rectangular: curves end at joints; rhombic: free ends), node positions
 * jittered and offsets random, k = 1 and 2 control points. */
#include <stdlib.h>
#include <string.h>

#include "test_util.h"

#include "cshell/design_family.h"
#include "cshell/design_terms.h"
#include "cshell/linkage.h"
#include "cshell/section.h"

typedef struct tdesign {
    cs_layout L;
    cs_design *d;
    double *q;
    int64_t nq;
} tdesign;

/* A lattice layout (nx × ny points, spacing dx, dy, turned by 0.3 rad) as a design with k control
 * points, nodes jittered by up to `jitter` and offsets uniform in ±offset. */
static void tdesign_build(bool rhombic, int64_t nx, int64_t ny, double dx, double dy, int64_t k, double jitter,
                          double offset, uint64_t seed, tdesign *t)
{
    cs_lattice_def ld = cs_lattice_def_default();
    ld.nx = nx, ld.ny = ny, ld.dx = dx, ld.dy = dy, ld.rotation = 0.3, ld.rhombic = rhombic, ld.control_points = k;
    cs_error err;
    if (cs_layout_lattice(&ld, &t->L, &err) != CS_OK) fail_msg("lattice: %s", err.message);
    cs_design_def base = cs_design_def_default();
    cs_design_def dd = cs_layout_design_def(&t->L, &base);
    t->d = cs_design_create(&dd, &err);
    if (!t->d) fail_msg("cs_design_create: %s", err.message);
    t->nq = cs_design_nvars(t->d);
    t->q = cs_malloc(sizeof(double) * (size_t)t->nq);
    cs_layout_q(&t->L, t->q);
    cs_test_rng rng = {seed};
    int64_t nn = cs_design_nnodes(t->d);
    for (int64_t i = 0; i < 2 * nn; ++i) t->q[i] += jitter * cs_test_uniform(&rng, -1, 1);
    for (int64_t i = 2 * nn; i < t->nq; ++i) t->q[i] = offset * cs_test_uniform(&rng, -1, 1);
}

static void tdesign_free(tdesign *t)
{
    cs_design_destroy(&t->d);
    cs_layout_free(&t->L);
    cs_free(t->q);
}

/* The flat linkage of t at its q (dl keeps the arrays; free both). */
static cs_linkage *flat_linkage(const tdesign *t, const cs_rod_edge_props *props, cs_design_linkage *dl)
{
    cs_error err;
    if (cs_design_to_linkage_def(t->d, t->q, props, dl, &err) != CS_OK) fail_msg("to_linkage_def: %s", err.message);
    cs_linkage *lk = cs_linkage_create(&dl->def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    return lk;
}

static double dot(const double *a, const double *b, int64_t n)
{
    double s = 0;
    for (int64_t i = 0; i < n; ++i) s += a[i] * b[i];
    return s;
}

static void random_vec(cs_test_rng *rng, double *v, int64_t n, double amp)
{
    for (int64_t i = 0; i < n; ++i) v[i] = amp * cs_test_uniform(rng, -1, 1);
}

/* x = q + h v */
static void step(const double *q, const double *v, double h, int64_t n, double *x)
{
    for (int64_t i = 0; i < n; ++i) x[i] = q[i] + h * v[i];
}

typedef struct trial {
    bool rhombic;
    int64_t nx, ny, k;
} trial;

static const trial trials[] = {{false, 4, 3, 1}, {false, 3, 4, 2}, {true, 5, 5, 1}, {true, 5, 4, 2}};
enum { NTRIALS = sizeof trials / sizeof trials[0] };

static void trial_build(int tr, uint64_t seed, tdesign *t)
{
    const trial *o = &trials[tr];
    tdesign_build(o->rhombic, o->nx, o->ny, 1.0, 0.9, o->k, 0.12, 0.12, seed, t);
}

/* ---------------------------------------------------------------------------------- */
/* Fairness */

/* A cross of two curves (k = 0): the centre is pulled to the mean of the four free ends, which are
 * fixed at their reference positions: R = (|r_c|² + Σ |x_i − x_i,ref|²) / (2 l0²). */
static void fairness_hand_values(void **state)
{
    (void)state;
    int64_t c0[3] = {0, 1, 2}, c1[3] = {3, 1, 4};
    cs_design_curve cv[2] = {{3, c0, false}, {3, c1, false}};
    cs_design_def dd = cs_design_def_default();
    dd.nnodes = 5, dd.ncurves = 2, dd.curves = cv, dd.control_points = 0;
    cs_design *d = cs_design_create(&dd, NULL);
    assert_non_null(d);
    double qref[10] = {-1, 0, 0.2, 0.1, 1, 0, 0, -1, 0, 1};
    cs_fairness_def fd = cs_fairness_def_default();
    fd.l0 = 2, fd.q_ref = qref;
    cs_fairness *f = cs_fairness_create(d, &fd, NULL);
    assert_non_null(f);
    assert_int_equal(cs_fairness_npoints(f), 5);
    for (int64_t i = 0; i < 5; ++i) assert_int_equal(cs_fairness_fixed(f, i), i != 1);
    double v, g[10];
    assert_int_equal(cs_fairness_eval(f, qref, &v, g, NULL), CS_OK);
    double expect = (0.2 * 0.2 + 0.1 * 0.1) / (2 * 4.0);
    CS_CHECK_REL("cross: R_ip at q_ref vs hand value", fabs(v - expect) / expect, 1e-15);
    /* moving a free end by (0.3, 0) adds its own residual and shifts the centre's mean by 0.3/4 */
    double q[10];
    memcpy(q, qref, sizeof q);
    q[0] += 0.3;
    assert_int_equal(cs_fairness_eval(f, q, &v, NULL, NULL), CS_OK);
    double rc = 0.2 - 0.3 / 4;
    expect = (rc * rc + 0.1 * 0.1 + 0.3 * 0.3) / (2 * 4.0);
    CS_CHECK_REL("cross: R_ip after moving a free end", fabs(v - expect) / expect, 1e-15);
    cs_fairness_destroy(&f);
    assert_null(f);
    /* fixing the centre too: R = Σ |x − x_ref|² / (2 l0²) */
    int64_t fix[1] = {1};
    fd.nfixed = 1, fd.fixed = fix;
    f = cs_fairness_create(d, &fd, NULL);
    assert_true(cs_fairness_fixed(f, 1));
    assert_int_equal(cs_fairness_eval(f, q, &v, NULL, NULL), CS_OK);
    expect = 0.3 * 0.3 / (2 * 4.0);
    CS_CHECK_REL("cross: R_ip with the centre fixed", fabs(v - expect) / expect, 1e-15);
    cs_fairness_destroy(&f);
    cs_design_destroy(&d);
}

/* Fixed points of lattices: rectangular (curves end at joints) fixes the four corners only, where
 * both curves end; rhombic fixes its free ends and corner joints; a regular straight lattice has
 * R_ip = 0 (every point is the mean of its in-neighbours), a jittered one R_ip > 0. */
static void fairness_lattice_graph(void **state)
{
    (void)state;
    for (int rh = 0; rh < 2; ++rh)
        for (int64_t k = 1; k <= 2; ++k) {
            tdesign t;
            tdesign_build(rh, 5, 4, 1.0, 0.8, k, 0, 0, 1, &t);
            cs_fairness_def fd = cs_fairness_def_default();
            fd.l0 = 5, fd.q_ref = t.q;
            cs_fairness *f = cs_fairness_create(t.d, &fd, NULL);
            assert_non_null(f);
            int64_t nn = cs_design_nnodes(t.d), nfixed = 0, nfree_end_fixed = 0, nfree = 0;
            for (int64_t i = 0; i < cs_fairness_npoints(f); ++i) {
                if (!cs_fairness_fixed(f, i)) continue;
                assert_true(i < nn); /* control points are never fixed */
                ++nfixed;
                if (cs_design_node_joint(t.d, i) < 0) ++nfree_end_fixed;
            }
            for (int64_t i = 0; i < nn; ++i) nfree += cs_design_node_joint(t.d, i) < 0;
            printf("    %s k %lld: %lld nodes (%lld free ends), %lld fixed points\n", rh ? "rhombic" : "rectangular",
                   (long long)k, (long long)nn, (long long)nfree, (long long)nfixed);
            assert_int_equal(nfree_end_fixed, nfree); /* every free end is fixed */
            if (!rh) assert_int_equal(nfixed, 4);
            double v;
            assert_int_equal(cs_fairness_eval(f, t.q, &v, NULL, NULL), CS_OK);
            CS_CHECK_REL("regular lattice: R_ip (abs.)", v, 1e-30);
            cs_test_rng rng = {7};
            double *q = cs_malloc(sizeof(double) * (size_t)t.nq);
            memcpy(q, t.q, sizeof(double) * (size_t)t.nq);
            for (int64_t i = 0; i < 2 * nn; ++i) q[i] += 0.05 * cs_test_uniform(&rng, -1, 1);
            assert_int_equal(cs_fairness_eval(f, q, &v, NULL, NULL), CS_OK);
            assert_true(v > 1e-6);
            cs_free(q);
            cs_fairness_destroy(&f);
            tdesign_free(&t);
        }
}

/* Gradient (random directions and every coordinate) and exact HVP against central differences. */
static void fairness_fd(void **state)
{
    (void)state;
    cs_test_rng rng = {99};
    const double h = 1e-6;
    for (int tr = 0; tr < NTRIALS; ++tr) {
        tdesign t;
        trial_build(tr, 10 + (uint64_t)tr, &t);
        int64_t n = t.nq;
        cs_fairness_def fd = cs_fairness_def_default();
        fd.l0 = 4, fd.q_ref = t.q;
        cs_fairness *f = cs_fairness_create(t.d, &fd, NULL);
        assert_non_null(f);
        double *q = cs_malloc(sizeof(double) * (size_t)n), *x = cs_malloc(sizeof(double) * (size_t)n);
        double *v = cs_malloc(sizeof(double) * (size_t)n), *g = cs_malloc(sizeof(double) * (size_t)n);
        double *gp = cs_malloc(sizeof(double) * (size_t)n), *gm = cs_malloc(sizeof(double) * (size_t)n);
        double *hv = cs_malloc(sizeof(double) * (size_t)n), *fdh = cs_malloc(sizeof(double) * (size_t)n);
        double *fdg = cs_malloc(sizeof(double) * (size_t)n);
        /* evaluate away from q_ref so that the fixed rows have residuals too */
        memcpy(q, t.q, sizeof(double) * (size_t)n);
        random_vec(&rng, v, n, 0.05);
        step(t.q, v, 1, n, q);
        double R, Rp, Rm, gerr = 0, herr = 0;
        assert_int_equal(cs_fairness_eval(f, q, &R, g, NULL), CS_OK);
        for (int64_t i = 0; i < n; ++i) {
            memcpy(x, q, sizeof(double) * (size_t)n), x[i] += h;
            assert_int_equal(cs_fairness_eval(f, x, &Rp, NULL, NULL), CS_OK);
            x[i] -= 2 * h;
            assert_int_equal(cs_fairness_eval(f, x, &Rm, NULL, NULL), CS_OK);
            fdg[i] = (Rp - Rm) / (2 * h);
        }
        double gcol = cs_test_rel_err(g, fdg, (size_t)n, 1e-12);
        for (int rep = 0; rep < 3; ++rep) {
            random_vec(&rng, v, n, 1);
            step(q, v, h, n, x);
            assert_int_equal(cs_fairness_eval(f, x, &Rp, gp, NULL), CS_OK);
            step(q, v, -h, n, x);
            assert_int_equal(cs_fairness_eval(f, x, &Rm, gm, NULL), CS_OK);
            double dd = (Rp - Rm) / (2 * h), an = dot(g, v, n);
            gerr = fmax(gerr, fabs(an - dd) / fabs(dd));
            for (int64_t i = 0; i < n; ++i) fdh[i] = (gp[i] - gm[i]) / (2 * h);
            assert_int_equal(cs_fairness_hvp(f, q, v, hv, NULL), CS_OK);
            herr = fmax(herr, cs_test_rel_err(hv, fdh, (size_t)n, 1e-12));
        }
        /* the HVP is symmetric: u.(H v) = v.(H u) */
        random_vec(&rng, v, n, 1), random_vec(&rng, x, n, 1);
        assert_int_equal(cs_fairness_hvp(f, q, v, hv, NULL), CS_OK);
        assert_int_equal(cs_fairness_hvp(f, q, x, fdh, NULL), CS_OK);
        double serr = fabs(dot(x, hv, n) - dot(v, fdh, n)) / sqrt(dot(hv, hv, n) * dot(x, x, n));
        printf("    trial %d (%s %lldx%lld, k %lld): %lld vars, R_ip = %.6e, h = %.0e\n", tr,
               trials[tr].rhombic ? "rhombic" : "rectangular", (long long)trials[tr].nx, (long long)trials[tr].ny,
               (long long)trials[tr].k, (long long)n, R, h);
        CS_CHECK_REL("gradient vs central diff. (every coordinate)", gcol, 5e-9);
        CS_CHECK_REL("gradient vs central diff. (random directions)", gerr, 5e-9);
        CS_CHECK_REL("HVP vs central diff. of the gradient", herr, 5e-9);
        CS_CHECK_REL("HVP symmetry", serr, 1e-14);
        cs_free(q), cs_free(x), cs_free(v), cs_free(g), cs_free(gp), cs_free(gm), cs_free(hv), cs_free(fdh), cs_free(fdg);
        cs_fairness_destroy(&f);
        tdesign_free(&t);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Rest-curvature regularizer */

/* The path graph: a constant curvature gives 0; a bump δ at one vertex costs δ² per neighbour,
 * two inside a segment and at a joint the curve goes on through, one at the curve's last vertex. */
static void curvature_reg_graph(void **state)
{
    (void)state;
    tdesign t;
    trial_build(0, 3, &t);
    cs_design *d = t.d;
    int64_t N = cs_design_edges_per_segment(d), n = cs_design_rest_nparams(d, N), blk = 5 * N - 3;
    int64_t ns = cs_design_nsegments(d);
    double *p = cs_malloc(sizeof(double) * (size_t)n), kappa0, v;
    assert_int_equal(cs_design_rest_params(d, t.q, n, p, NULL), CS_OK);
    assert_int_equal(cs_curvature_reg_scale(d, p, n, &kappa0, NULL), CS_OK);
    for (int64_t s = 0; s < ns; ++s)
        for (int64_t i = 1; i < N; ++i) p[blk * s + N + 2 * (i - 1)] = 0.3, p[blk * s + N + 2 * (i - 1) + 1] = -0.1;
    assert_int_equal(cs_curvature_reg_eval(d, p, n, kappa0, &v, NULL, NULL), CS_OK);
    CS_CHECK_REL("constant curvature: R_kappa (abs.)", fabs(v), 1e-30);
    /* segment 0 and 1 lie on curve 0 (3 joints per row: segments 0..2), segment 2 ends it */
    int64_t c0, c1, c2, c3;
    cs_design_segment(d, 0, &c0, NULL, NULL), cs_design_segment(d, 1, &c1, NULL, NULL);
    cs_design_segment(d, 2, &c2, NULL, NULL), cs_design_segment(d, 3, &c3, NULL, NULL);
    assert_true(c0 == c1 && c1 == c2 && c2 != c3);
    const double delta = 0.01;
    struct {
        int64_t seg, vtx;
        double neighbours;
        const char *what;
    } cases[] = {{0, 4, 2, "inner vertex"}, {0, 1, 1, "first vertex of a curve"}, {0, N - 1, 2, "joint, curve goes on"},
                 {1, 1, 2, "joint, leaving side"}, {2, N - 1, 1, "last vertex of a curve"}};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        double *kv = p + blk * cases[c].seg + N + 2 * (cases[c].vtx - 1);
        kv[0] += delta;
        assert_int_equal(cs_curvature_reg_eval(d, p, n, kappa0, &v, NULL, NULL), CS_OK);
        kv[0] -= delta;
        double expect = cases[c].neighbours * delta * delta / (2 * kappa0);
        char label[96];
        snprintf(label, sizeof label, "bump at %s (%g neighbours)", cases[c].what, cases[c].neighbours);
        CS_CHECK_REL(label, fabs(v - expect) / expect, 1e-12);
    }
    /* κ̄0: the mean of the linkage segment rods' total rest lengths */
    cs_rod_edge_props pr = {1.0, {1.0, 0.0, 1.0}, 1.0, 0.0};
    cs_design_linkage dl;
    cs_linkage *lk = flat_linkage(&t, &pr, &dl);
    double sum = 0;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        for (int64_t j = 0; j < cs_rod_nedges(rod); ++j) sum += cs_rod_rest_lengths(rod)[j];
    }
    CS_CHECK_REL("kappa0 vs mean rod rest length", fabs(kappa0 - sum / (double)ns) / kappa0, 1e-14);
    cs_linkage_destroy(&lk);
    cs_design_linkage_free(&dl);
    cs_free(p);
    tdesign_free(&t);
}

/* ∂R/∂p and the HVP in p (exact for a quadratic), the gradient in q against central differences,
 * and the Gauss-Newton product: u.(GN v) = (J u)ᵀ (L/κ̄0) (J v) with J u, J v from differences. */
static void curvature_reg_fd(void **state)
{
    (void)state;
    cs_test_rng rng = {5};
    const double h = 1e-6;
    for (int tr = 0; tr < NTRIALS; ++tr) {
        tdesign t;
        trial_build(tr, 20 + (uint64_t)tr, &t);
        cs_design *d = t.d;
        int64_t nq = t.nq, n = cs_design_rest_nparams(d, cs_design_edges_per_segment(d));
        double *p = cs_malloc(sizeof(double) * (size_t)n), *x = cs_malloc(sizeof(double) * (size_t)n);
        double *gp = cs_malloc(sizeof(double) * (size_t)n), *v = cs_malloc(sizeof(double) * (size_t)n);
        double *hv = cs_malloc(sizeof(double) * (size_t)n), *fd = cs_malloc(sizeof(double) * (size_t)n);
        double *g2 = cs_malloc(sizeof(double) * (size_t)n);
        double *gq = cs_malloc(sizeof(double) * (size_t)nq), *xq = cs_malloc(sizeof(double) * (size_t)nq);
        double *vq = cs_malloc(sizeof(double) * (size_t)nq), *uq = cs_malloc(sizeof(double) * (size_t)nq);
        double *hq = cs_malloc(sizeof(double) * (size_t)nq);
        double *ju = cs_malloc(sizeof(double) * (size_t)n), *jv = cs_malloc(sizeof(double) * (size_t)n);
        double kappa0, R, Rp, Rm;
        assert_int_equal(cs_design_rest_params(d, t.q, n, p, NULL), CS_OK);
        assert_int_equal(cs_curvature_reg_scale(d, p, n, &kappa0, NULL), CS_OK);
        assert_int_equal(cs_curvature_reg_eval(d, p, n, kappa0, &R, gp, NULL), CS_OK);
        /* p level */
        random_vec(&rng, v, n, 1);
        step(p, v, h, n, x);
        assert_int_equal(cs_curvature_reg_eval(d, x, n, kappa0, &Rp, g2, NULL), CS_OK);
        step(p, v, -h, n, x);
        assert_int_equal(cs_curvature_reg_eval(d, x, n, kappa0, &Rm, fd, NULL), CS_OK);
        double perr = fabs(dot(gp, v, n) - (Rp - Rm) / (2 * h)) / fabs((Rp - Rm) / (2 * h));
        for (int64_t i = 0; i < n; ++i) fd[i] = (g2[i] - fd[i]) / (2 * h);
        assert_int_equal(cs_curvature_reg_hvp(d, v, n, kappa0, hv, NULL), CS_OK);
        double phv = cs_test_rel_err(hv, fd, (size_t)n, 1e-12);
        /* q level */
        double Rq, qerr = 0;
        assert_int_equal(cs_curvature_reg_eval_q(d, t.q, kappa0, &Rq, gq, NULL), CS_OK);
        assert_true(Rq == R);
        for (int rep = 0; rep < 3; ++rep) {
            random_vec(&rng, vq, nq, 1);
            step(t.q, vq, h, nq, xq);
            assert_int_equal(cs_curvature_reg_eval_q(d, xq, kappa0, &Rp, NULL, NULL), CS_OK);
            step(t.q, vq, -h, nq, xq);
            assert_int_equal(cs_curvature_reg_eval_q(d, xq, kappa0, &Rm, NULL, NULL), CS_OK);
            double dd = (Rp - Rm) / (2 * h);
            qerr = fmax(qerr, fabs(dot(gq, vq, nq) - dd) / fabs(dd));
        }
        /* Gauss-Newton product */
        random_vec(&rng, vq, nq, 1), random_vec(&rng, uq, nq, 1);
        for (int w = 0; w < 2; ++w) {
            const double *dir = w ? uq : vq;
            double *jd = w ? ju : jv;
            step(t.q, dir, h, nq, xq);
            assert_int_equal(cs_design_rest_params(d, xq, n, x, NULL), CS_OK);
            step(t.q, dir, -h, nq, xq);
            assert_int_equal(cs_design_rest_params(d, xq, n, jd, NULL), CS_OK);
            for (int64_t i = 0; i < n; ++i) jd[i] = (x[i] - jd[i]) / (2 * h);
        }
        assert_int_equal(cs_curvature_reg_gn_hvp_q(d, t.q, kappa0, vq, hq, NULL), CS_OK);
        assert_int_equal(cs_curvature_reg_hvp(d, jv, n, kappa0, hv, NULL), CS_OK);
        double lhs = dot(uq, hq, nq), rhs = dot(ju, hv, n), gnerr = fabs(lhs - rhs) / fabs(rhs);
        printf("    trial %d: %lld vars, %lld rest params, kappa0 = %.4f m, R_kappa = %.6e, h = %.0e\n", tr,
               (long long)nq, (long long)n, kappa0, R, h);
        CS_CHECK_REL("dR/dp vs central diff.", perr, 5e-9);
        CS_CHECK_REL("HVP in p vs central diff. of dR/dp", phv, 2e-10);
        CS_CHECK_REL("dR/dq vs central diff. (random directions)", qerr, 3e-7);
        CS_CHECK_REL("Gauss-Newton u.(H v) vs (J u).(L/kappa0)(J v)", gnerr, 1e-7);
        cs_free(p), cs_free(x), cs_free(gp), cs_free(v), cs_free(hv), cs_free(fd), cs_free(g2), cs_free(gq);
        cs_free(xq), cs_free(vq), cs_free(uq), cs_free(hq), cs_free(ju), cs_free(jv);
        tdesign_free(&t);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Flat opening angles and the constraint */

/* α equals the opening angles of the flat linkage built from the same design. */
static void flat_angles_match_linkage(void **state)
{
    (void)state;
    cs_rod_edge_props pr = {1.0, {1.0, 0.0, 1.0}, 1.0, 0.0};
    double worst = 0;
    for (int tr = 0; tr < NTRIALS; ++tr) {
        tdesign t;
        trial_build(tr, 30 + (uint64_t)tr, &t);
        int64_t nj = cs_design_njoints(t.d);
        double *a = cs_malloc(sizeof(double) * (size_t)nj), *b = cs_malloc(sizeof(double) * (size_t)nj);
        cs_error err;
        if (cs_flat_angles(t.d, t.q, a, &err) != CS_OK) fail_msg("flat angles: %s", err.message);
        cs_design_linkage dl;
        cs_linkage *lk = flat_linkage(&t, &pr, &dl);
        assert_int_equal(cs_linkage_njoints(lk), nj);
        cs_linkage_opening_angles(lk, cs_linkage_state(lk), b);
        double lo = INFINITY, hi = 0;
        for (int64_t j = 0; j < nj; ++j) {
            worst = fmax(worst, fabs(a[j] - b[j]));
            lo = fmin(lo, a[j]), hi = fmax(hi, a[j]);
        }
        printf("    trial %d: %lld joints, alpha in [%.4f, %.4f] rad\n", tr, (long long)nj, lo, hi);
        cs_linkage_destroy(&lk);
        cs_design_linkage_free(&dl);
        cs_free(a), cs_free(b);
        tdesign_free(&t);
    }
    CS_CHECK_REL("alpha vs linkage opening angles (abs., rad)", worst, 1e-12);
}

/* w.α VJP against central differences; the constraint's gradient (one- and two-sided) too. */
static void flat_angles_fd(void **state)
{
    (void)state;
    cs_test_rng rng = {17};
    const double h = 1e-6;
    for (int tr = 0; tr < NTRIALS; ++tr) {
        tdesign t;
        trial_build(tr, 40 + (uint64_t)tr, &t);
        int64_t nq = t.nq, nj = cs_design_njoints(t.d);
        double *w = cs_malloc(sizeof(double) * (size_t)nj), *ap = cs_malloc(sizeof(double) * (size_t)nj);
        double *am = cs_malloc(sizeof(double) * (size_t)nj), *gq = cs_malloc(sizeof(double) * (size_t)nq);
        double *v = cs_malloc(sizeof(double) * (size_t)nq), *x = cs_malloc(sizeof(double) * (size_t)nq);
        double *fdc = cs_malloc(sizeof(double) * (size_t)nq);
        double verr = 0, cerr[2] = {0, 0};
        random_vec(&rng, w, nj, 1);
        assert_int_equal(cs_flat_angles_vjp(t.d, t.q, w, gq, NULL), CS_OK);
        for (int64_t i = 0; i < nq; ++i) {
            memcpy(x, t.q, sizeof(double) * (size_t)nq), x[i] += h;
            assert_int_equal(cs_flat_angles(t.d, x, ap, NULL), CS_OK);
            x[i] -= 2 * h;
            assert_int_equal(cs_flat_angles(t.d, x, am, NULL), CS_OK);
            double s = 0;
            for (int64_t j = 0; j < nj; ++j) s += w[j] * (ap[j] - am[j]) / (2 * h);
            fdc[i] = s;
        }
        verr = cs_test_rel_err(gq, fdc, (size_t)nq, 1e-12);
        for (int two = 0; two < 2; ++two) {
            cs_min_angle_def md = cs_min_angle_def_default();
            md.two_sided = two, md.s = 0.05; /* s large enough that several joints carry weight */
            double c, cp, cm;
            assert_int_equal(cs_min_angle_constraint(t.d, t.q, &md, &c, gq, NULL, NULL), CS_OK);
            for (int rep = 0; rep < 3; ++rep) {
                random_vec(&rng, v, nq, 1);
                step(t.q, v, h, nq, x);
                assert_int_equal(cs_min_angle_constraint(t.d, x, &md, &cp, NULL, NULL, NULL), CS_OK);
                step(t.q, v, -h, nq, x);
                assert_int_equal(cs_min_angle_constraint(t.d, x, &md, &cm, NULL, NULL, NULL), CS_OK);
                double dd = (cp - cm) / (2 * h);
                cerr[two] = fmax(cerr[two], fabs(dot(gq, v, nq) - dd) / fabs(dd));
            }
        }
        printf("    trial %d: %lld vars, %lld joints, h = %.0e\n", tr, (long long)nq, (long long)nj, h);
        CS_CHECK_REL("angle VJP vs central diff. (every coordinate)", verr, 3e-8);
        CS_CHECK_REL("constraint gradient vs central diff.", cerr[0], 3e-8);
        CS_CHECK_REL("two-sided constraint gradient vs central diff.", cerr[1], 5e-7);
        cs_free(w), cs_free(ap), cs_free(am), cs_free(gq), cs_free(v), cs_free(x), cs_free(fdc);
        tdesign_free(&t);
    }
}

/* −LSE lies within [min − s log n, min], stays finite far from 0, and its gradient sums to 1. */
static void soft_min_bounds(void **state)
{
    (void)state;
    cs_test_rng rng = {23};
    double x[64], g[64], worst_gap = 0;
    for (int rep = 0; rep < 50; ++rep) {
        int64_t n = 1 + rep % 64;
        double s = rep % 2 ? 0.01 : 0.3, m = INFINITY, sum = 0;
        for (int64_t i = 0; i < n; ++i) x[i] = cs_test_uniform(&rng, 0.01, 3.0), m = fmin(m, x[i]);
        double v = cs_soft_min(n, x, s, g);
        for (int64_t i = 0; i < n; ++i) sum += g[i];
        assert_true(v <= m && v >= m - s * log((double)n) - 1e-15);
        assert_true(fabs(sum - 1) < 1e-14);
        worst_gap = fmax(worst_gap, (m - v) / (s * log((double)n > 1 ? (double)n : 2)));
    }
    printf("    largest (min - softmin) / (s log n) over 50 draws: %.3f\n", worst_gap);
    /* n equal values: exactly min − s log n; far from 0 without overflow */
    for (int i = 0; i < 8; ++i) x[i] = 100.0;
    double v = cs_soft_min(8, x, 0.01, NULL);
    CS_CHECK_REL("8 equal values at 100: min - s log 8", fabs(v - (100 - 0.01 * log(8.0))) / 100, 1e-15);
    x[0] = -1e4, x[1] = 1e4;
    v = cs_soft_min(2, x, 0.01, g);
    assert_true(v == -1e4 && g[0] == 1 && g[1] == 0);
}

/* Straight rhombic lattices: every joint has α = 2 atan(dx/dy) (family-0 diagonal to family-1
 * diagonal, + π); a squashed one violates the constraint, a square one satisfies it. */
static void min_angle_constraint_values(void **state)
{
    (void)state;
    const double dxs[2] = {1.0, 0.01};
    for (int c = 0; c < 2; ++c) {
        tdesign t;
        tdesign_build(true, 5, 5, dxs[c], 1.0, 1, 0, 0, 1, &t);
        int64_t nj = cs_design_njoints(t.d);
        double *a = cs_malloc(sizeof(double) * (size_t)nj), val, worst = 0;
        cs_min_angle_def md = cs_min_angle_def_default();
        cs_error err;
        if (cs_min_angle_constraint(t.d, t.q, &md, &val, NULL, a, &err) != CS_OK) fail_msg("%s", err.message);
        double expect = 2 * atan(dxs[c] / 1.0);
        for (int64_t j = 0; j < nj; ++j) worst = fmax(worst, fabs(a[j] - expect));
        double cexp = expect - md.s * log((double)nj) - md.epsilon;
        printf("    dx %.2f: %lld joints, alpha %.6f rad, c = %.6f\n", dxs[c], (long long)nj, expect, val);
        CS_CHECK_REL("straight lattice: alpha vs 2 atan(dx/dy) (abs.)", worst, 1e-12);
        CS_CHECK_REL("c = alpha - s log n - epsilon (abs.)", fabs(val - cexp), 1e-12);
        assert_true(c == 0 ? val > 0 : val < 0);
        /* two-sided: π − α is the smaller side for neither case here, the value drops by s log 2 at most */
        md.two_sided = true;
        double v2;
        assert_int_equal(cs_min_angle_constraint(t.d, t.q, &md, &v2, NULL, NULL, NULL), CS_OK);
        assert_true(v2 <= val + 1e-15 && v2 >= val - md.s * log(2.0) - 1e-12);
        cs_free(a);
        tdesign_free(&t);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Von Mises p-norm */

static void stress_pnorm_bounds(void **state)
{
    (void)state;
    tdesign t;
    trial_build(0, 50, &t);
    cs_rod_edge_props pr = {1e4, {1e-2, 0, 2e-2}, 1e-2, 0};
    cs_design_linkage dl;
    cs_linkage *lk = flat_linkage(&t, &pr, &dl);
    int64_t nv = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)nv);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)nv);
    cs_test_rng rng = {3};
    for (int64_t i = 9 * cs_linkage_njoints(lk); i < nv; ++i) q[i] += cs_test_uniform(&rng, -1e-3, 1e-3);
    assert_int_equal(cs_linkage_set_state(lk, q, NULL), CS_OK);
    cs_section_def sd = cs_section_def_default();
    sd.kind = CS_SECTION_RECTANGLE, sd.width = 0.01, sd.height = 0.003, sd.mesh_size = 0.05;
    cs_section *sec = cs_section_create(&sd, NULL);
    assert_non_null(sec);
    int64_t ns = cs_linkage_nsegments(lk), n = cs_linkage_von_mises_count(lk);
    cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)ns);
    for (int64_t s = 0; s < ns; ++s) mat[s] = (cs_stress_material){sec, 1e9, 4e8};
    double *sv = cs_malloc(sizeof(double) * (size_t)n), vmax, val, m2;
    assert_int_equal(cs_linkage_von_mises(lk, q, mat, sv, &vmax, NULL), CS_OK);
    const double ps[3] = {2, 8, 64};
    for (int k = 0; k < 3; ++k) {
        assert_int_equal(cs_linkage_von_mises_pnorm(lk, q, mat, ps[k], &val, &m2, NULL, NULL, NULL), CS_OK);
        double direct = 0; /* in MPa: σ^64 in Pa would overflow */
        for (int64_t i = 0; i < n; ++i) direct += pow(sv[i] * 1e-6, ps[k]);
        direct = 1e6 * pow(direct, 1 / ps[k]);
        printf("    p = %g: p-norm %.6e Pa, max %.6e Pa, ratio %.4f (bound n^(1/p) = %.4f)\n", ps[k], val, vmax,
               val / vmax, pow((double)n, 1 / ps[k]));
        assert_true(m2 == vmax && vmax > 1e3);
        assert_true(val >= vmax && val <= pow((double)n, 1 / ps[k]) * vmax * (1 + 1e-14));
        CS_CHECK_REL("p-norm vs direct sum", fabs(val - direct) / direct, 1e-13);
    }
    cs_error err;
    assert_int_equal(cs_linkage_von_mises_pnorm(lk, q, mat, 0.5, &val, NULL, NULL, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "exponent"));
    cs_free(sv), cs_free(mat), cs_free(q);
    cs_section_destroy(&sec);
    cs_linkage_destroy(&lk);
    cs_design_linkage_free(&dl);
    tdesign_free(&t);
}

/* ---------------------------------------------------------------------------------- */
/* As design terms of the optimization problem (cshell/design_opt.h) */

/* eval and hvp add into their outputs what the plain functions return (p: the linkage's rest
 * parameters, the rest vector without its joint positions). */
static void design_terms_as_opt_terms(void **state)
{
    (void)state;
    tdesign t;
    trial_build(1, 70, &t);
    cs_design *d = t.d;
    int64_t nq = t.nq, n = cs_design_rest_nparams(d, cs_design_edges_per_segment(d));
    int64_t np = n - 3 * cs_design_njoints(d);
    double *p = cs_malloc(sizeof(double) * (size_t)n), *gq = cs_malloc(sizeof(double) * (size_t)nq);
    double *ref = cs_malloc(sizeof(double) * (size_t)n), *gp = cs_malloc(sizeof(double) * (size_t)n);
    double *dq = cs_malloc(sizeof(double) * (size_t)nq), *dp = cs_malloc(sizeof(double) * (size_t)n);
    cs_test_rng rng = {71};
    random_vec(&rng, dq, nq, 1), random_vec(&rng, dp, n, 1);
    assert_int_equal(cs_design_rest_params(d, t.q, n, p, NULL), CS_OK);
    cs_fairness_def fd = cs_fairness_def_default();
    fd.q_ref = t.q, fd.l0 = 3;
    cs_fairness *f = cs_fairness_create(d, &fd, NULL);
    double kappa0, v, v2, worst = 0;
    assert_int_equal(cs_curvature_reg_scale(d, p, np, &kappa0, NULL), CS_OK);
    cs_curvature_reg_term ct = {d, kappa0};
    cs_design_term terms[2] = {cs_fairness_design_term(f, 2.0), cs_curvature_reg_design_term(&ct, 3.0)};
    assert_true(terms[0].weight == 2.0 && terms[1].weight == 3.0);
    for (int k = 0; k < 2; ++k) {
        for (int hv = 0; hv < 2; ++hv) {
            for (int64_t i = 0; i < nq; ++i) gq[i] = 1;
            for (int64_t i = 0; i < np; ++i) gp[i] = 1;
            if (hv) assert_int_equal(terms[k].hvp(terms[k].ctx, t.q, p, dq, dp, gq, gp, NULL), CS_OK);
            else assert_int_equal(terms[k].eval(terms[k].ctx, t.q, p, &v, gq, gp, NULL), CS_OK);
            /* the plain function's output, in the slot the term fills; the other keeps its ones */
            double *out = k == 0 ? gq : gp, *other = k == 0 ? gp : gq;
            int64_t m = k == 0 ? nq : np, mo = k == 0 ? np : nq;
            if (k == 0 && hv) assert_int_equal(cs_fairness_hvp(f, t.q, dq, ref, NULL), CS_OK);
            if (k == 0 && !hv) assert_int_equal(cs_fairness_eval(f, t.q, &v2, ref, NULL), CS_OK);
            if (k == 1 && hv) assert_int_equal(cs_curvature_reg_hvp(d, dp, np, kappa0, ref, NULL), CS_OK);
            if (k == 1 && !hv) assert_int_equal(cs_curvature_reg_eval(d, p, np, kappa0, &v2, ref, NULL), CS_OK);
            if (!hv) assert_true(v == v2);
            for (int64_t i = 0; i < m; ++i) worst = fmax(worst, fabs(out[i] - 1 - ref[i]) / fmax(fabs(ref[i]), 1));
            for (int64_t i = 0; i < mo; ++i) assert_true(other[i] == 1);
        }
    }
    /* the R_κ term on the linkage's parameters equals the q-level value */
    assert_int_equal(cs_curvature_reg_eval_q(d, t.q, kappa0, &v2, NULL, NULL), CS_OK);
    assert_int_equal(terms[1].eval(terms[1].ctx, t.q, p, &v, NULL, NULL, NULL), CS_OK);
    assert_true(v == v2);
    CS_CHECK_REL("term outputs vs plain functions (added)", worst, 1e-15);
    cs_fairness_destroy(&f);
    cs_free(p), cs_free(gq), cs_free(ref), cs_free(gp), cs_free(dq), cs_free(dp);
    tdesign_free(&t);
}

/* ---------------------------------------------------------------------------------- */
/* Invalid input */

static void design_terms_invalid_input(void **state)
{
    (void)state;
    tdesign t;
    trial_build(2, 60, &t);
    cs_design *d = t.d;
    int64_t nq = t.nq, n = cs_design_rest_nparams(d, cs_design_edges_per_segment(d));
    double *q = cs_malloc(sizeof(double) * (size_t)nq), *g = cs_malloc(sizeof(double) * (size_t)nq);
    double *p = cs_malloc(sizeof(double) * (size_t)n), v;
    cs_error err;
    /* fairness */
    cs_fairness_def fd = cs_fairness_def_default();
    assert_null(cs_fairness_create(d, &fd, &err)); /* no q_ref */
    assert_non_null(strstr(err.message, "q_ref"));
    fd.q_ref = t.q, fd.l0 = 0;
    assert_null(cs_fairness_create(d, &fd, &err));
    assert_non_null(strstr(err.message, "l0"));
    fd.l0 = 1;
    int64_t bad[1] = {100000};
    fd.nfixed = 1, fd.fixed = bad;
    assert_null(cs_fairness_create(d, &fd, &err));
    assert_non_null(strstr(err.message, "fixed[0]"));
    fd.nfixed = 0;
    cs_fairness *f = cs_fairness_create(d, &fd, &err);
    assert_non_null(f);
    memcpy(q, t.q, sizeof(double) * (size_t)nq);
    q[3] = NAN;
    assert_int_equal(cs_fairness_eval(f, q, &v, g, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "not finite"));
    int64_t a, b;
    cs_design_segment(d, 0, NULL, &a, &b);
    memcpy(q, t.q, sizeof(double) * (size_t)nq);
    q[2 * b] = q[2 * a], q[2 * b + 1] = q[2 * a + 1];
    assert_int_equal(cs_fairness_eval(f, q, &v, g, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "coincide"));
    assert_int_equal(cs_fairness_hvp(f, t.q, NULL, g, &err), CS_ERR_INVALID);
    cs_fairness_destroy(&f);
    cs_fairness_destroy(&f); /* NULL is fine */
    /* curvature regularizer */
    assert_int_equal(cs_design_rest_params(d, t.q, n, p, NULL), CS_OK);
    assert_int_equal(cs_curvature_reg_eval(d, p, n - 1, 1.0, &v, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "expected"));
    assert_int_equal(cs_curvature_reg_eval(d, p, n, 0.0, &v, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "kappa0"));
    assert_int_equal(cs_curvature_reg_eval_q(d, t.q, -1.0, &v, g, &err), CS_ERR_INVALID);
    p[0] = INFINITY;
    assert_int_equal(cs_curvature_reg_eval(d, p, n, 1.0, &v, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_curvature_reg_eval_q(d, q, 1.0, &v, g, &err), CS_ERR_INVALID); /* coincident nodes */
    /* constraint */
    cs_min_angle_def md = cs_min_angle_def_default();
    md.s = 0;
    assert_int_equal(cs_min_angle_constraint(d, t.q, &md, &v, g, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "s = 0"));
    md = cs_min_angle_def_default();
    assert_int_equal(cs_min_angle_constraint(d, q, &md, &v, g, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_flat_angles(d, t.q, NULL, &err), CS_ERR_INVALID);
    cs_free(q), cs_free(g), cs_free(p);
    tdesign_free(&t);
    /* an odd cycle of three curves: no two-colouring of the curves, as the linkage refuses */
    int64_t c0[4] = {3, 0, 2, 4}, c1[4] = {5, 0, 1, 6}, c2[4] = {7, 1, 2, 8};
    cs_design_curve cv[3] = {{4, c0, false}, {4, c1, false}, {4, c2, false}};
    cs_design_def dd = cs_design_def_default();
    dd.nnodes = 9, dd.ncurves = 3, dd.curves = cv;
    cs_design *tri = cs_design_create(&dd, NULL);
    assert_non_null(tri);
    double xy[18] = {0, 0, 1, 0, 0.5, 0.8, -0.25, -0.4, 0.75, 1.2, -0.5, 0, 1.5, 0, 1.25, -0.4, 0.25, 1.2};
    double qt[18 + 9], alpha[3];
    memcpy(qt, xy, sizeof xy);
    for (int i = 18; i < 27; ++i) qt[i] = 0;
    assert_int_equal(cs_flat_angles(tri, qt, alpha, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "not bipartite"));
    cs_design_destroy(&tri);
    /* a design without joints has no angle to constrain */
    int64_t c3[2] = {0, 1};
    cs_design_curve one = {2, c3, false};
    dd.nnodes = 2, dd.ncurves = 1, dd.curves = &one;
    cs_design *lone = cs_design_create(&dd, NULL);
    double ql[5] = {0, 0, 1, 0, 0.1};
    assert_int_equal(cs_flat_angles(lone, ql, alpha, &err), CS_OK);
    assert_int_equal(cs_min_angle_constraint(lone, ql, &md, &v, NULL, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "no joints"));
    cs_design_destroy(&lone);
}

int test_design_terms_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fairness_hand_values),
        cmocka_unit_test(fairness_lattice_graph),
        cmocka_unit_test(fairness_fd),
        cmocka_unit_test(curvature_reg_graph),
        cmocka_unit_test(curvature_reg_fd),
        cmocka_unit_test(flat_angles_match_linkage),
        cmocka_unit_test(flat_angles_fd),
        cmocka_unit_test(soft_min_bounds),
        cmocka_unit_test(min_angle_constraint_values),
        cmocka_unit_test(stress_pnorm_bounds),
        cmocka_unit_test(design_terms_as_opt_terms),
        cmocka_unit_test(design_terms_invalid_input),
    };
    return cmocka_run_group_tests_name("design_terms", tests, NULL, NULL);
}
