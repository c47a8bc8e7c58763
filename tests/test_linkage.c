/* Linkage: finite-difference tests of the energy's gradient and Hessian in the reduced
 * variables (plain and average-angle), before and after re-basing the rotations; zero energy
 * and pantograph motion of a compatible rhombic grid under Newton; sparsity of the
 * average-angle Hessian; invalid topologies. */
#include "test_util.h"
#include "fd_check.h"
#include "linkage_net.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/kit.h"
#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"

/* ---------------------------------------------------------------------------------- */
/* Test linkages */

/* A rhombic grid: na rods of family A along u, nb rods of family B along w (angle beta from
 * u), joint (i, j) = i s w + j s u where A rod i meets B rod j, optional free stubs of length
 * stub at both ends of every rod. Curvature (bulge) and non-planarity are added by `shape`. */
typedef struct grid {
    int na, nb;
    double s, beta, stub;
    double bulge_in, bulge_out; /* amplitude of the rest-curve bulge, in plane and along z */
    double joint_z;             /* amplitude of random joint heights */
    double normal_tilt;         /* amplitude of random normal tilts */
    int64_t N;
    bool random_props, average, pin;
    uint64_t seed;
    int64_t nact;        /* actuated joints in average-angle mode (0 = all) */
    const int64_t *act;
    int threads;         /* assembly threads (0 = 1) */
} grid;

typedef struct grid_data {
    cs_linkage_def def;
    double *pos, *nrm, *pts;
    cs_linkage_segment_def *segs;
} grid_data;

static int64_t joint_id(const grid *g, int i, int j) { return (int64_t)i * g->nb + j; }

/* Rest polyline of 9 points from a to b with a sine bulge. */
static void bulged(const double a[3], const double b[3], double bin, double bout, double *p)
{
    double d[3], side[3], z[3] = {0, 0, 1};
    v3_sub(b, a, d);
    v3_cross(z, d, side);
    v3_normalize(side);
    for (int k = 0; k < 9; ++k) {
        double f = k / 8.0, w = sin(CS_PI * f);
        for (int c = 0; c < 3; ++c) p[3 * k + c] = a[c] + f * d[c] + w * (bin * side[c] + bout * z[c] * v3_norm(d));
    }
}

static cs_rod_edge_props props_for(const grid *g, cs_test_rng *rng)
{
    cs_rod_edge_props p = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    if (g->random_props) {
        p.EA = cs_test_uniform(rng, 1, 2);
        p.B[0] = cs_test_uniform(rng, 0.02, 0.04);
        p.B[2] = cs_test_uniform(rng, 0.04, 0.08);
        p.B[1] = cs_test_uniform(rng, -0.01, 0.01);
        p.GJ = cs_test_uniform(rng, 0.02, 0.05);
    }
    return p;
}

static void grid_build(const grid *g, grid_data *d)
{
    cs_test_rng rng = {g->seed ? g->seed : 99};
    int nj = g->na * g->nb;
    d->pos = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    d->nrm = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    int maxseg = g->na * (g->nb + 1) + g->nb * (g->na + 1);
    d->segs = cs_malloc(sizeof *d->segs * (size_t)maxseg);
    d->pts = cs_malloc(sizeof(double) * 27 * (size_t)maxseg);
    double u[3] = {1, 0, 0}, w[3] = {cos(g->beta), sin(g->beta), 0};
    for (int i = 0; i < g->na; ++i)
        for (int j = 0; j < g->nb; ++j) {
            double *p = d->pos + 3 * joint_id(g, i, j), *n = d->nrm + 3 * joint_id(g, i, j);
            for (int c = 0; c < 3; ++c) p[c] = i * g->s * w[c] + j * g->s * u[c];
            p[2] += g->joint_z * cs_test_uniform(&rng, -1, 1);
            v3_set(n, g->normal_tilt * cs_test_uniform(&rng, -1, 1), g->normal_tilt * cs_test_uniform(&rng, -1, 1), 1);
        }
    int ns = 0, rod = 0;
    /* family A first so that it gets colour 0 */
    for (int fam = 0; fam < 2; ++fam) {
        int nr = fam == 0 ? g->na : g->nb, nalong = fam == 0 ? g->nb : g->na;
        const double *dir = fam == 0 ? u : w;
        for (int r = 0; r < nr; ++r, ++rod) {
            for (int k = -1; k < nalong; ++k) {
                bool first = k == -1, last = k == nalong - 1;
                if ((first || last) && !(g->stub > 0)) continue;
                cs_linkage_segment_def sd = cs_linkage_segment_def_default();
                int64_t ja = first ? -1 : (fam == 0 ? joint_id(g, r, k) : joint_id(g, k, r));
                int64_t jb = last ? -1 : (fam == 0 ? joint_id(g, r, k + 1) : joint_id(g, k + 1, r));
                sd.joint_start = ja, sd.joint_end = jb;
                if (ja < 0) v3_axpy(d->pos + 3 * jb, -g->stub, dir, sd.free_start);
                if (jb < 0) v3_axpy(d->pos + 3 * ja, g->stub, dir, sd.free_end);
                const double *a = ja >= 0 ? d->pos + 3 * ja : sd.free_start;
                const double *b = jb >= 0 ? d->pos + 3 * jb : sd.free_end;
                if (g->bulge_in != 0 || g->bulge_out != 0) {
                    double *p = d->pts + 27 * ns;
                    bulged(a, b, g->bulge_in * cs_test_uniform(&rng, 0.5, 1), g->bulge_out * cs_test_uniform(&rng, -1, 1), p);
                    sd.npoints = 9, sd.points = p;
                }
                sd.props = props_for(g, &rng);
                sd.rod = rod;
                d->segs[ns++] = sd;
            }
        }
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = nj, def.joint_positions = d->pos, def.joint_normals = d->nrm;
    def.nsegments = ns, def.segments = d->segs;
    def.edges_per_segment = g->N;
    def.average_angle = g->average;
    def.pin_joint = g->pin ? 0 : -1;
    def.nactuated = g->nact, def.actuated = g->act;
    def.threads = g->threads;
    d->def = def;
}

static void grid_free(grid_data *d) { cs_free(d->pos), cs_free(d->nrm), cs_free(d->pts), cs_free(d->segs); }

static cs_linkage *grid_linkage(const grid *g)
{
    grid_data d;
    grid_build(g, &d);
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&d.def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    grid_free(&d);
    return lk;
}

/* The small curved, twisted, non-planar test linkage: 2 x 2 crossings with stubs. */
static grid curved_grid(bool average)
{
    grid g = {2, 2, 1.0, 1.1, 0.5, 0.15, 0.08, 0.1, 0.15, 5, true, average, false, 2024, 0, NULL, 0};
    return g;
}

/* Random perturbation of the accepted state (joints: p, ω, α, ℓ; segments: vertices, θ), then
 * accept it (fold ω, update frames). */
static double *perturb_and_accept(cs_linkage *lk, cs_test_rng *rng)
{
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    for (int64_t j = 0; j < nj; ++j) {
        double *v = q + cs_linkage_joint_var(lk, j);
        for (int c = 0; c < 3; ++c) v[CS_LINKAGE_P + c] += cs_test_uniform(rng, -0.02, 0.02);
        for (int c = 0; c < 3; ++c) v[CS_LINKAGE_OMEGA + c] += cs_test_uniform(rng, -0.15, 0.15);
        v[CS_LINKAGE_ALPHA] += cs_test_uniform(rng, -0.1, 0.1);
        v[CS_LINKAGE_LEN_A] *= cs_test_uniform(rng, 0.9, 1.1);
        v[CS_LINKAGE_LEN_B] *= cs_test_uniform(rng, 0.9, 1.1);
    }
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        for (int64_t k = 0; k < info.nvars; ++k) q[info.var_offset + k] += cs_test_uniform(rng, -0.02, 0.02);
    }
    /* Accepting re-bases rotations and frames but not the configuration: same energy. */
    double e_before = cs_linkage_energy(lk, q, NULL);
    cs_error err;
    if (cs_linkage_set_state(lk, q, &err) != CS_OK) fail_msg("cs_linkage_set_state: %s", err.message);
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 3; ++c) assert_true(q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_OMEGA + c] == 0.0);
    double e_after = cs_linkage_energy(lk, q, NULL);
    CS_CHECK_REL("energy unchanged by re-basing (accept)", fabs(e_after - e_before) / e_before, 1e-12);
    return q;
}

static void derivatives_check(grid g, int npoints, double attraction)
{
    bool average = g.average;
    cs_linkage *lk = grid_linkage(&g);
    assert_int_equal(cs_linkage_set_attraction(lk, attraction, NULL, NULL), CS_OK);
    cs_test_rng rng = {average ? 17u : 5u};
    printf("    %lld variables, %lld joints, %lld segments\n", (long long)cs_linkage_nvars(lk),
           (long long)cs_linkage_njoints(lk), (long long)cs_linkage_nsegments(lk));
    cs_test_fd_def d = cs_test_fd_def_default();
    d.tol_energy2 = 1e-5;
    for (int pass = 0; pass < npoints; ++pass) {
        /* pass 0: first perturbed point; pass 1: a new point after re-basing the rotations */
        double *q = perturb_and_accept(lk, &rng);
        cs_rod_energy_terms t;
        double e = cs_linkage_energy(lk, q, &t);
        printf("    point %d: energy %.6e (stretch %.3e bend %.3e twist %.3e)\n", pass, e, t.stretch, t.bend, t.twist);
        assert_true(t.stretch > 0 && t.bend > 0 && t.twist > 0);
        char label[96];
        snprintf(label, sizeof label, "%s (point %d)", average ? "avg-angle" : "plain", pass);
        cs_test_fd_expect_linkage(lk, q, &d, 11 + (uint64_t)pass, label);
        cs_free(q);
    }
    cs_linkage_destroy(&lk);
}

/* A snapshot taken at an accepted state and restored after further accepts gives back that state
 * exactly: same q, bit-identical energy and gradient (re-accepting the old q instead re-transports
 * the frames through the intermediate states and changes them by the holonomy of the loop). */
static void linkage_snapshot_restores_exactly(void **state)
{
    (void)state;
    grid g = curved_grid(true);
    cs_linkage *lk = grid_linkage(&g);
    cs_test_rng rng = {99u};
    double *q0 = perturb_and_accept(lk, &rng);
    int64_t n = cs_linkage_nvars(lk);
    double *snap = cs_malloc(sizeof(double) * (size_t)csi_lk_snapshot_size(lk));
    double *g0 = cs_malloc(sizeof(double) * (size_t)n), *g1 = cs_malloc(sizeof(double) * (size_t)n);
    double *q1 = cs_malloc(sizeof(double) * (size_t)n);
    cs_error err;
    csi_lk_snapshot_save(lk, snap);
    double e0 = cs_linkage_energy(lk, q0, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q0, g0, &err), CS_OK);
    cs_free(perturb_and_accept(lk, &rng)); /* two more accepted states */
    cs_free(perturb_and_accept(lk, &rng));
    csi_lk_snapshot_restore(lk, snap, q1);
    assert_memory_equal(q0, q1, sizeof(double) * (size_t)n);
    assert_true(cs_linkage_energy(lk, q1, NULL) == e0);
    assert_int_equal(cs_linkage_gradient(lk, q1, g1, &err), CS_OK);
    assert_memory_equal(g0, g1, sizeof(double) * (size_t)n);
    printf("    restored energy %.17g = saved\n", e0);
    cs_free(q0), cs_free(q1), cs_free(g0), cs_free(g1), cs_free(snap);
    cs_linkage_destroy(&lk);
}

/* Largest |ℓ(q2) − (ℓ(q0) + t0·(e(q1) − e(q0)))| over the non-joint edges: how far the edges at q2
 * are from the first-order lengths of the straight step from the accepted q0 to q1. */
static double length_excess(cs_linkage *lk, const double *q0, const double *q1, const double *q2)
{
    double worst = 0.0;
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        int64_t nx = cs_rod_nvars(cs_linkage_segment_rod(lk, s)), ne = cs_rod_nedges(cs_linkage_segment_rod(lk, s));
        double *x = cs_malloc(sizeof(double) * (size_t)(3 * nx));
        assert_true(cs_linkage_rod_state(lk, q0, s, x) && cs_linkage_rod_state(lk, q1, s, x + nx) &&
                    cs_linkage_rod_state(lk, q2, s, x + 2 * nx));
        for (int64_t i = (info.joint_start >= 0); i < ne - (info.joint_end >= 0); ++i) {
            double e0[3], e1[3], e2[3], de[3];
            v3_sub(x + 3 * (i + 1), x + 3 * i, e0);
            v3_sub(x + nx + 3 * (i + 1), x + nx + 3 * i, e1);
            v3_sub(x + 2 * nx + 3 * (i + 1), x + 2 * nx + 3 * i, e2);
            v3_sub(e1, e0, de);
            double l0 = v3_norm(e0);
            worst = fmax(worst, fabs(v3_norm(e2) - (l0 + v3_dot(e0, de) / l0)));
        }
        cs_free(x);
    }
    return worst;
}

/* The retraction of Newton's trial points (retract.c): it removes the second-order stretch of a
 * straight step (length excess down by orders of magnitude), its correction is second order in
 * the step (so the search path leaves q0 along d), and it moves vertex positions only: fixed
 * variables and the joints' rotations, angles and edge lengths keep their values. */
static void linkage_retraction_second_order(void **state)
{
    (void)state;
    grid g = curved_grid(true);
    cs_linkage *lk = grid_linkage(&g);
    cs_test_rng rng = {7u};
    double *q0 = perturb_and_accept(lk, &rng);
    int64_t n = cs_linkage_nvars(lk), fixed_var = cs_linkage_joint_var(lk, 1) + CS_LINKAGE_P + 2;
    assert_int_equal(cs_linkage_set_fixed(lk, fixed_var, true, NULL), CS_OK);
    double *d = cs_malloc(sizeof(double) * (size_t)n), *q1 = cs_malloc(sizeof(double) * (size_t)n);
    double *q2 = cs_malloc(sizeof(double) * (size_t)n);
    const bool *fixed = cs_linkage_fixed(lk);
    for (int64_t i = 0; i < n; ++i) d[i] = fixed[i] ? 0.0 : cs_test_uniform(&rng, -1, 1);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) /* rotations and angles: radians */
        for (int c = CS_LINKAGE_OMEGA; c <= CS_LINKAGE_ALPHA; ++c) d[cs_linkage_joint_var(lk, j) + c] *= 0.5;
    cs_model m = cs_linkage_model(lk);
    double ratio_prev = 0.0, gain_prev = 0.0;
    for (int k = 0; k < 3; ++k) {
        double a = 0.01 / (double)(1 << k), cn = 0.0;
        for (int64_t i = 0; i < n; ++i) q1[i] = q2[i] = q0[i] + a * d[i];
        assert_int_equal(m.retract(m.ctx, q0, q2, NULL), CS_OK);
        for (int64_t i = 0; i < n; ++i) {
            cn = fmax(cn, fabs(q2[i] - q1[i]));
            if (fixed[i]) assert_true(q2[i] == q1[i]);
        }
        for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
            for (int c = CS_LINKAGE_OMEGA; c < CS_JV_N; ++c)
                assert_true(q2[cs_linkage_joint_var(lk, j) + c] == q1[cs_linkage_joint_var(lk, j) + c]);
        double before = length_excess(lk, q0, q1, q1), after = length_excess(lk, q0, q1, q2), ratio = cn / (a * a);
        printf("    step %.4f: length excess %.3e -> %.3e, |correction| / step^2 = %.4f\n", a, before, after, ratio);
        /* excess O(a²) removed up to O(a⁴): the remaining fraction falls ~4x per halving */
        assert_true(after <= 0.1 * before);
        if (k > 0) {
            assert_true(after / before <= 0.35 * gain_prev);
            CS_CHECK_REL("retraction correction is second order", fabs(ratio - ratio_prev) / ratio, 0.15);
        }
        ratio_prev = ratio, gain_prev = after / before;
    }
    cs_free(q0), cs_free(q1), cs_free(q2), cs_free(d);
    cs_linkage_destroy(&lk);
}

/* The model's fused gradient_hessian equals cs_linkage_gradient and cs_linkage_hessian bit for
 * bit (the Newton iterates must not depend on which path computed them). */
static void linkage_fused_gradient_hessian(void **state)
{
    (void)state;
    grid g = curved_grid(true);
    cs_linkage *lk = grid_linkage(&g);
    cs_test_rng rng = {5u};
    double *q = perturb_and_accept(lk, &rng);
    int64_t n = cs_linkage_nvars(lk);
    double *g1 = cs_malloc(sizeof(double) * (size_t)n), *g2 = cs_malloc(sizeof(double) * (size_t)n);
    cs_sparse *h1 = cs_linkage_hessian_pattern(lk, NULL), *h2 = cs_linkage_hessian_pattern(lk, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q, g1, NULL), CS_OK);
    assert_int_equal(cs_linkage_hessian(lk, q, h1, NULL), CS_OK);
    cs_model m = cs_linkage_model(lk);
    assert_non_null(m.gradient_hessian);
    for (int rep = 0; rep < 2; ++rep) { /* twice: the assembly's scratch must come back clean */
        cs_sparse_zero(h2);
        assert_int_equal(m.gradient_hessian(m.ctx, q, g2, h2, NULL), CS_OK);
        assert_memory_equal(g1, g2, sizeof(double) * (size_t)n);
        assert_memory_equal(h1->values, h2->values, sizeof(double) * (size_t)h1->nnz);
    }
    printf("    %lld variables, %lld Hessian entries: fused gradient and Hessian identical\n", (long long)n,
           (long long)h1->nnz);
    cs_free(q), cs_free(g1), cs_free(g2);
    cs_sparse_destroy(&h1), cs_sparse_destroy(&h2);
    cs_linkage_destroy(&lk);
}

static void linkage_gradient_hessian_plain(void **state)
{
    (void)state;
    derivatives_check(curved_grid(false), 2, 0.0);
}

static void linkage_gradient_hessian_average_angle(void **state)
{
    (void)state;
    derivatives_check(curved_grid(true), 2, 0.0);
}

/* The finite-difference check with the assembly on two threads (a 3 x 3 grid: 24 segments), in
 * 16 random directions: the columns' hundred thousand energies are each a team's fork and join,
 * slow on a machine whose cores are busy, and the pattern does not depend on the threads. */
static void linkage_gradient_hessian_two_threads(void **state)
{
    (void)state;
    grid g = curved_grid(true);
    g.na = g.nb = 3, g.threads = 2;
    cs_linkage *lk = grid_linkage(&g);
    if (csi_lk_team(lk) < 2) skip(); /* OpenMP allows one thread here (OMP_NUM_THREADS, one core) */
    assert_int_equal(cs_linkage_set_attraction(lk, 1e-3, NULL, NULL), CS_OK);
    cs_test_rng rng = {23u};
    double *q = perturb_and_accept(lk, &rng);
    cs_test_fd_def d = cs_test_fd_def_default();
    d.tol_energy2 = 1e-5, d.ndirections = 16, d.seed = 31;
    cs_test_fd_report r = cs_test_fd_check_linkage(lk, q, &d);
    cs_test_fd_expect("avg-angle, 2 threads", &r, &d);
    cs_free(q);
    cs_linkage_destroy(&lk);
}

/* Energy, gradient, Hessian (alone and fused) and the gradient's curvature bitwise equal for 1, 2
 * and 3 assembly threads, on a 4 x 5 grid with stubs (49 segments) in average-angle mode with the
 * attraction; likewise the failure at a degenerate joint edge (the first failing segment named),
 * after which the assembly's scratch is clean. */
typedef struct threads_eval {
    double e, *g, *gf, *c;
    cs_rod_energy_terms t;
    cs_sparse *h, *hf;
    char msg_g[CS_ERROR_MSG_LEN], msg_h[CS_ERROR_MSG_LEN];
} threads_eval;

static void threads_evaluate(cs_linkage *lk, const double *q, const double *bad, const double *d, threads_eval *r)
{
    cs_model m = cs_linkage_model(lk);
    cs_error err;
    r->e = cs_linkage_energy(lk, q, &r->t);
    assert_int_equal(cs_linkage_gradient(lk, q, r->g, NULL), CS_OK);
    assert_int_equal(cs_linkage_hessian(lk, q, r->h, NULL), CS_OK);
    cs_sparse_zero(r->hf);
    assert_int_equal(m.gradient_hessian(m.ctx, q, r->gf, r->hf, NULL), CS_OK);
    assert_int_equal(cs_linkage_gradient_curvature(lk, q, NULL, d, r->c, NULL), CS_OK);
    assert_true(isinf(cs_linkage_energy(lk, bad, NULL)));
    assert_int_equal(cs_linkage_gradient(lk, bad, r->gf, &err), CS_ERR_NUMERIC);
    snprintf(r->msg_g, sizeof r->msg_g, "%s", err.message);
    assert_int_equal(cs_linkage_hessian(lk, bad, r->hf, &err), CS_ERR_NUMERIC);
    snprintf(r->msg_h, sizeof r->msg_h, "%s", err.message);
    cs_sparse_zero(r->hf); /* after the failure: the same Hessian again */
    assert_int_equal(m.gradient_hessian(m.ctx, q, r->gf, r->hf, NULL), CS_OK);
}

static void linkage_threads_identical(void **state)
{
    (void)state;
    grid g = curved_grid(true);
    g.na = 4, g.nb = 5;
    cs_linkage *lk = grid_linkage(&g);
    assert_int_equal(cs_linkage_set_attraction(lk, 1e-3, NULL, NULL), CS_OK);
    assert_int_equal(cs_linkage_set_threads(lk, 0, NULL), CS_ERR_INVALID);
    assert_int_equal(cs_linkage_threads(lk), 1);
    cs_test_rng rng = {7u};
    double *q = perturb_and_accept(lk, &rng);
    int64_t n = cs_linkage_nvars(lk);
    double *d = cs_malloc(sizeof(double) * (size_t)n), *bad = cs_malloc(sizeof(double) * (size_t)n);
    for (int64_t i = 0; i < n; ++i) d[i] = cs_test_uniform(&rng, -1, 1);
    memcpy(bad, q, sizeof(double) * (size_t)n);
    bad[cs_linkage_joint_var(lk, 7) + CS_LINKAGE_LEN_B] = 0.0; /* a zero joint edge: degenerate */
    threads_eval r[3];
    for (int k = 0; k < 3; ++k) {
        r[k].g = cs_malloc(sizeof(double) * 3 * (size_t)n), r[k].gf = r[k].g + n, r[k].c = r[k].gf + n;
        r[k].h = cs_linkage_hessian_pattern(lk, NULL), r[k].hf = cs_linkage_hessian_pattern(lk, NULL);
        assert_int_equal(cs_linkage_set_threads(lk, k + 1, NULL), CS_OK);
        assert_int_equal(cs_linkage_threads(lk), k + 1);
        if (k > 0 && csi_lk_team(lk) < 2) skip(); /* OpenMP allows one thread here */
        threads_evaluate(lk, q, bad, d, &r[k]);
    }
    int64_t nnz = r[0].h->nnz;
    assert_memory_equal(r[0].gf, r[0].g, sizeof(double) * (size_t)n);
    assert_memory_equal(r[0].hf->values, r[0].h->values, sizeof(double) * (size_t)nnz);
    assert_non_null(strstr(r[0].msg_g, "degenerate joint edge"));
    for (int k = 1; k < 3; ++k) {
        assert_memory_equal(&r[k].e, &r[0].e, sizeof(double));
        assert_memory_equal(&r[k].t, &r[0].t, sizeof r[0].t);
        assert_memory_equal(r[k].g, r[0].g, sizeof(double) * 3 * (size_t)n);
        assert_memory_equal(r[k].h->values, r[0].h->values, sizeof(double) * (size_t)nnz);
        assert_memory_equal(r[k].hf->values, r[0].h->values, sizeof(double) * (size_t)nnz);
        assert_string_equal(r[k].msg_g, r[0].msg_g);
        assert_string_equal(r[k].msg_h, r[0].msg_h);
    }
    printf("    %lld variables, %lld segments, %lld Hessian entries: 1, 2 and 3 threads bitwise equal (%s)\n",
           (long long)n, (long long)cs_linkage_nsegments(lk), (long long)nnz, r[0].msg_g);
    for (int k = 0; k < 3; ++k) cs_free(r[k].g), cs_sparse_destroy(&r[k].h), cs_sparse_destroy(&r[k].hf);
    cs_free(q), cs_free(d), cs_free(bad);
    cs_linkage_destroy(&lk);
}

/* On the kit's design threads (cs_kit_parallel_for holds OpenMP at one thread there) a linkage
 * asking for two assembly threads gets a team of one: t designs use t cores, not 2 t; on the
 * calling thread, after them, two again. */
typedef struct kit_team {
    cs_linkage *lk[2];
    int team[2];
} kit_team;

static cs_status kit_team_job(void *ctx, int k, cs_error *err)
{
    (void)err;
    kit_team *t = ctx;
    t->team[k] = csi_lk_team(t->lk[k]);
    return CS_OK;
}

static void linkage_threads_on_kit_threads(void **state)
{
    (void)state;
    grid g = curved_grid(true);
    g.threads = 2;
    kit_team t = {{grid_linkage(&g), grid_linkage(&g)}, {0, 0}};
    if (csi_lk_team(t.lk[0]) < 2) skip(); /* OpenMP allows one thread here */
    assert_int_equal(cs_kit_parallel_for(2, 2, kit_team_job, &t, NULL), CS_OK);
    printf("    teams on the design threads: %d and %d; after them: %d\n", t.team[0], t.team[1], csi_lk_team(t.lk[0]));
    assert_int_equal(t.team[0], 1);
    assert_int_equal(t.team[1], 1);
    assert_int_equal(csi_lk_team(t.lk[0]), 2);
    cs_linkage_destroy(&t.lk[0]), cs_linkage_destroy(&t.lk[1]);
}

/* Joints where rods end (valence 2 and 3: a 2 x 3 grid without stubs), with a subset of the
 * joints actuated in a non-monotone order. */
static void linkage_gradient_hessian_rod_ends_subset_actuated(void **state)
{
    (void)state;
    static const int64_t act[3] = {4, 1, 3};
    grid g = curved_grid(true);
    g.nb = 3, g.stub = 0, g.nact = 3, g.act = act;
    derivatives_check(g, 1, 0.0);
}

/* The torque ∂E/∂ᾱ equals the sum of the plain opening-angle gradients at the same state, and
 * the average-angle variables reproduce the plain opening angles and their mean. */
static void linkage_torque_matches_plain_gradient(void **state)
{
    (void)state;
    grid gp = curved_grid(false), ga = curved_grid(true);
    cs_linkage *lp = grid_linkage(&gp), *la = grid_linkage(&ga);
    cs_test_rng rng = {31};
    double *q = perturb_and_accept(lp, &rng);
    int64_t n = cs_linkage_nvars(lp), nj = cs_linkage_njoints(lp);
    assert_int_equal(n, cs_linkage_nvars(la));
    /* convert: same state in average-angle variables */
    double *alpha = cs_malloc(sizeof(double) * (size_t)nj), *qa = cs_malloc(sizeof(double) * (size_t)n);
    cs_linkage_opening_angles(lp, q, alpha);
    memcpy(qa, q, sizeof(double) * (size_t)n);
    double mean = 0, a = 0;
    for (int64_t j = 0; j < nj; ++j) mean += alpha[j] / (double)nj;
    for (int64_t j = 0; j + 1 < nj; ++j) {
        a += alpha[j] - mean;
        qa[cs_linkage_joint_var(la, j) + CS_LINKAGE_ALPHA] = a;
    }
    qa[cs_linkage_average_angle_index(la)] = mean;
    assert_int_equal(cs_linkage_average_angle_index(la), cs_linkage_joint_var(la, nj - 1) + CS_LINKAGE_ALPHA);
    /* the linkages share their rest shapes; copy the accepted frames by accepting the same state
     * reached from the same initial state */
    double *back = cs_malloc(sizeof(double) * (size_t)nj);
    cs_linkage_opening_angles(la, qa, back);
    CS_CHECK_REL("opening angles through the average-angle map", cs_test_rel_err(back, alpha, (size_t)nj, 1e-12), 1e-14);
    cs_free(q), cs_free(qa);
    cs_linkage_destroy(&lp), cs_linkage_destroy(&la);
    /* torque on identical states: build both at their initial states (identical frames) */
    lp = grid_linkage(&gp), la = grid_linkage(&ga);
    double *g = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lp, cs_linkage_state(lp), g, NULL), CS_OK);
    double sum = 0, tau = 0;
    for (int64_t j = 0; j < nj; ++j) sum += g[cs_linkage_joint_var(lp, j) + CS_LINKAGE_ALPHA];
    cs_error err;
    if (cs_linkage_torque(la, cs_linkage_state(la), &tau, &err) != CS_OK) fail_msg("torque: %s", err.message);
    printf("    torque %.12e, sum of dE/dalpha_k %.12e\n", tau, sum);
    CS_CHECK_REL("torque = sum of plain dE/dalpha", fabs(tau - sum) / fmax(fabs(sum), 1e-12), 1e-10);
    assert_true(fabs(sum) > 1e-6);
    assert_int_equal(cs_linkage_torque(lp, cs_linkage_state(lp), &tau, &err), CS_ERR_INVALID);
    cs_free(g), cs_free(alpha), cs_free(back);
    cs_linkage_destroy(&lp), cs_linkage_destroy(&la);
}

/* ---------------------------------------------------------------------------------- */
/* Compatible rhombic grid: zero energy at rest, pantograph under ᾱ */

static double max_abs(const double *v, int64_t n)
{
    double m = 0;
    for (int64_t k = 0; k < n; ++k) m = fmax(m, fabs(v[k]));
    return m;
}

static void linkage_flat_grid_pantograph(void **state)
{
    (void)state;
    grid g = {3, 3, 1.0, CS_PI / 3, 0.4, 0, 0, 0, 0, 6, false, true, true, 7, 0, NULL, 0};
    cs_linkage *lk = grid_linkage(&g);
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n), *gr = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    double e0 = cs_linkage_energy(lk, q, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q, gr, NULL), CS_OK);
    printf("    rest state: energy %.3e, max |gradient| %.3e (%lld variables)\n", e0, max_abs(gr, n), (long long)n);
    assert_true(e0 < 1e-24);
    assert_true(max_abs(gr, n) < 1e-12);
    int64_t ib = cs_linkage_average_angle_index(lk);
    const double alpha0 = q[ib];
    CS_CHECK_REL("initial mean opening angle = 60 deg", fabs(alpha0 - CS_PI / 3) / (CS_PI / 3), 1e-12);
    cs_model m = cs_linkage_model(lk);
    cs_newton_def nd = cs_newton_def_default();
    cs_error err;
    cs_newton *solver = cs_newton_create(&m, cs_linkage_fixed(lk), &nd, &err);
    if (!solver) fail_msg("newton: %s", err.message);
    double *alpha = cs_malloc(sizeof(double) * (size_t)nj);
    const double steps[] = {0.1, 0.2, 0.3, 0.45, 0.6, 0.3, 0.0, -0.15, -0.3, -0.45};
    double worst_e = 0, worst_pos = 0;
    for (size_t k = 0; k < sizeof steps / sizeof steps[0]; ++k) {
        double delta = steps[k];
        q[ib] = alpha0 + delta;
        cs_newton_report rep;
        cs_status st = cs_newton_solve(solver, q, &rep, &err);
        if (st != CS_OK) fail_msg("newton at delta %.2f: %s (%s)", delta, cs_status_name(st), err.message);
        double e = cs_linkage_energy(lk, q, NULL);
        cs_linkage_opening_angles(lk, q, alpha);
        double spread = 0;
        for (int64_t j = 0; j < nj; ++j) spread = fmax(spread, fabs(alpha[j] - (alpha0 + delta)));
        /* sheared lattice: joint (i, j) = p00 + i s w' + j s u', u' and w' turned by ∓Δ/2 */
        double u[3] = {1, 0, 0}, w[3] = {cos(g.beta), sin(g.beta), 0}, z[3] = {0, 0, 1};
        v3_rotate(z, -0.5 * delta, u, u);
        v3_rotate(z, 0.5 * delta, w, w);
        double dev = 0;
        const double *p00 = q + cs_linkage_joint_var(lk, 0);
        for (int i = 0; i < g.na; ++i)
            for (int j = 0; j < g.nb; ++j) {
                const double *p = q + cs_linkage_joint_var(lk, joint_id(&g, i, j));
                for (int c = 0; c < 3; ++c) dev = fmax(dev, fabs(p[c] - p00[c] - i * g.s * w[c] - j * g.s * u[c]));
            }
        printf("    mean angle %+.2f rad from rest: %2d iterations, energy %.3e, |g| %.1e, "
               "angle spread %.1e, lattice deviation %.1e, stable %d\n",
               delta, rep.iterations, e, rep.grad_norm, spread, dev, rep.stable);
        worst_e = fmax(worst_e, e), worst_pos = fmax(worst_pos, fmax(dev, spread));
        assert_true(rep.stable);
    }
    /* energy scale: EA s = 1 J; a 1e-3 strain costs ~5e-7 J */
    printf("    worst energy %.3e J (tol 1e-22), worst position/angle deviation %.3e (tol 3e-11)\n", worst_e, worst_pos);
    assert_true(worst_e < 1e-22);
    assert_true(worst_pos < 3e-11);
    cs_newton_destroy(&solver);
    cs_free(q), cs_free(gr), cs_free(alpha);
    cs_linkage_destroy(&lk);
}

/* Newton on the curved linkage at ᾱ + dabar, rigid motion removed by a pinned joint and/or the
 * joint attraction; returns the report, the elastic energy and the torque at the solution. */
static cs_newton_report curved_equilibrium(bool pin, double attraction, double dabar, double *elastic, double *tau)
{
    grid g = curved_grid(true);
    g.pin = pin;
    g.N = 8;
    cs_linkage *lk = grid_linkage(&g);
    assert_int_equal(cs_linkage_set_attraction(lk, attraction, NULL, NULL), CS_OK);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    q[cs_linkage_average_angle_index(lk)] += dabar;
    cs_model m = cs_linkage_model(lk);
    cs_newton_def nd = cs_newton_def_default();
    cs_error err;
    cs_newton *solver = cs_newton_create(&m, cs_linkage_fixed(lk), &nd, &err);
    assert_non_null(solver);
    cs_newton_report rep;
    cs_status st = cs_newton_solve(solver, q, &rep, &err);
    printf("    %s after %d iterations: energy %.6e, |g| %.2e (from %.2e), stable %d\n", cs_status_name(st),
           rep.iterations, rep.energy, rep.grad_norm, rep.grad_norm0, rep.stable);
    assert_int_equal(st, CS_OK);
    cs_rod_energy_terms t;
    cs_linkage_energy(lk, q, &t);
    *elastic = t.stretch + t.bend + t.twist;
    assert_int_equal(cs_linkage_torque(lk, q, tau, NULL), CS_OK);
    cs_newton_destroy(&solver);
    cs_free(q);
    cs_linkage_destroy(&lk);
    return rep;
}

/* An incompatible (curved, non-planar) linkage deploys under Newton with one joint pinned and
 * ᾱ fixed: converges to a stable equilibrium with zero free gradient, and its torque ∂E/∂ᾱ is
 * the derivative of the equilibrium energy E*(ᾱ) (every other variable is at equilibrium, so only
 * the explicit ᾱ-dependence is left), measured by central differences of two nearby solves. */
static void linkage_curved_newton_converges(void **state)
{
    (void)state;
    const double h = 1e-3;
    double e, tau, ep, em, unused;
    cs_newton_report rep = curved_equilibrium(true, 0.0, 0.2, &e, &tau);
    assert_true(rep.grad_norm <= 1e-8 * rep.grad_norm0);
    assert_true(rep.stable);
    curved_equilibrium(true, 0.0, 0.2 + h, &ep, &unused);
    curved_equilibrium(true, 0.0, 0.2 - h, &em, &unused);
    double fd = (ep - em) / (2 * h);
    printf("    torque at the equilibrium %.9e N m, dE*/dabar by central differences (h %.0e) %.9e\n", tau, h, fd);
    assert_true(fabs(fd) > 1e-3 * e); /* a real torque, not a vanishing one */
    CS_CHECK_REL("torque vs dE*/dabar of nearby equilibria", fabs(tau - fd) / fabs(fd), 2e-6);
}

/* The joint attraction (rigid-motion removal without a pin) is part of the derivatives. */
static void linkage_gradient_hessian_attraction(void **state)
{
    (void)state;
    derivatives_check(curved_grid(true), 1, 1e-2);
}

/* With the attraction of thesis §3.4 (weight 1e-5) instead of a pinned joint: no rigid null
 * space (stable), and nearly the pinned elastic energy. */
static void linkage_attraction_replaces_pin(void **state)
{
    (void)state;
    double e_pin, e_attr, tau;
    bool stable_pin = curved_equilibrium(true, 0.0, 0.2, &e_pin, &tau).stable;
    bool stable_attr = curved_equilibrium(false, 1e-5, 0.2, &e_attr, &tau).stable;
    printf("    elastic energy pinned %.9e, with attraction %.9e, stable %d/%d\n", e_pin, e_attr, stable_pin,
           stable_attr);
    assert_true(stable_pin && stable_attr);
    CS_CHECK_REL("elastic energy with attraction vs pinned joint", fabs(e_attr - e_pin) / e_pin, 5e-7);
}

/* The average-angle Hessian has O(n_joints) more non-zeros than the plain one. */
static void linkage_average_angle_sparsity(void **state)
{
    (void)state;
    double per_joint[3];
    const int sizes[3] = {3, 6, 10};
    for (int k = 0; k < 3; ++k) {
        grid g = {sizes[k], sizes[k], 1.0, 1.2, 0.3, 0, 0, 0, 0, 5, false, false, false, 3, 0, NULL, 0};
        cs_linkage *lp = grid_linkage(&g);
        g.average = true;
        cs_linkage *la = grid_linkage(&g);
        cs_sparse *hp = cs_linkage_hessian_pattern(lp, NULL), *ha = cs_linkage_hessian_pattern(la, NULL);
        int64_t nj = cs_linkage_njoints(lp), ib = cs_linkage_average_angle_index(la);
        int64_t col = 0;
        for (int64_t i = 0; i < ha->n; ++i) col += cs_sparse_find(ha, i, ib) >= 0;
        per_joint[k] = (double)(ha->nnz - hp->nnz) / (double)nj;
        printf("    %2dx%-2d grid: %4lld joints, %6lld vars, nnz plain %7lld, average-angle %7lld "
               "(+%.1f per joint), entries in the abar column %lld\n",
               sizes[k], sizes[k], (long long)nj, (long long)ha->n, (long long)hp->nnz, (long long)ha->nnz,
               per_joint[k], (long long)col);
        assert_true(ha->nnz > hp->nnz);
        assert_true(col <= 60 * nj);
        cs_sparse_destroy(&hp), cs_sparse_destroy(&ha);
        cs_linkage_destroy(&lp), cs_linkage_destroy(&la);
    }
    /* constant growth per joint: the largest grid adds at most 1.2 times the smallest's rate */
    printf("    growth per joint %.1f, %.1f, %.1f (tol: ratio <= 1.2)\n", per_joint[0], per_joint[1], per_joint[2]);
    assert_true(per_joint[2] <= 1.2 * per_joint[0]);
    assert_true(per_joint[2] <= 120);
}

/* ---------------------------------------------------------------------------------- */
/* Invalid definitions */

static void expect_error(const cs_linkage_def *def, const char *fragment) { cs_test_expect_linkage_error(def, fragment); }

static void linkage_invalid_definitions(void **state)
{
    (void)state;
    const cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    /* Three rods crossing pairwise: a triangle in the rod graph (odd cycle). */
    double tri[9] = {0, 0, 0, 2, 0, 0, 1, 1.7, 0};
    cs_linkage_segment_def s[9];
    int ns = 0;
    const int64_t ends[3][2] = {{0, 1}, {1, 2}, {2, 0}};
    for (int r = 0; r < 3; ++r) {
        /* rod r through joints ends[r][0] -> ends[r][1] with stubs */
        const double *a = tri + 3 * ends[r][0], *b = tri + 3 * ends[r][1];
        double d[3];
        v3_sub(b, a, d);
        for (int k = 0; k < 3; ++k) {
            s[ns] = cs_linkage_segment_def_default();
            s[ns].props = pr, s[ns].rod = r;
            s[ns].joint_start = k == 0 ? -1 : ends[r][k - 1];
            s[ns].joint_end = k == 2 ? -1 : ends[r][k];
            v3_axpy(a, -0.3, d, s[ns].free_start);
            v3_axpy(b, 0.3, d, s[ns].free_end);
            ++ns;
        }
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 3, def.joint_positions = tri, def.nsegments = ns, def.segments = s;
    expect_error(&def, "not bipartite");
    expect_error(&def, "odd cycle through joints");

    /* Three rods at one joint. */
    double pos3[3] = {0, 0, 0};
    cs_linkage_segment_def t[3];
    for (int r = 0; r < 3; ++r) {
        t[r] = cs_linkage_segment_def_default();
        t[r].props = pr, t[r].rod = r, t[r].joint_start = 0;
        v3_set(t[r].free_end, cos(2 * CS_PI * r / 3), sin(2 * CS_PI * r / 3), 0);
    }
    cs_linkage_def d3 = cs_linkage_def_default();
    d3.njoints = 1, d3.joint_positions = pos3, d3.nsegments = 3, d3.segments = t;
    expect_error(&d3, "joint 0 is shared by three rods");

    /* Zero-length segment: a free end on its joint. */
    d3.nsegments = 2;
    t[1].free_end[0] = 0, t[1].free_end[1] = 0;
    expect_error(&d3, "segment 1 has zero length");

    /* A rest polyline that turns back on itself (a hairpin: out along x and back): no frame can be
     * transported through the cusp. */
    t[1].free_end[0] = 0, t[1].free_end[1] = 1;
    const double hairpin[9] = {0, 0, 0, 1, 0, 0, 0.5, 0, 0};
    t[0].npoints = 3, t[0].points = hairpin;
    v3_set(t[0].free_end, 0.5, 0, 0);
    expect_error(&d3, "segment 0: rod rest polyline folds back at vertex");
    t[0].npoints = 0, t[0].points = NULL;

    /* N < 5. */
    grid g = {2, 2, 1.0, 1.1, 0.4, 0, 0, 0, 0, 4, false, false, false, 1, 0, NULL, 0};
    grid_data gd;
    grid_build(&g, &gd);
    expect_error(&gd.def, "edges_per_segment must be at least 5");
    gd.def.edges_per_segment = 5;
    cs_linkage *ok = cs_linkage_create(&gd.def, NULL);
    assert_non_null(ok);
    cs_linkage_destroy(&ok);
    /* Segments of one rod must chain through joints, and be consecutive. */
    int64_t j0 = gd.segs[1].joint_start, j1 = gd.segs[1].joint_end;
    gd.segs[1].joint_start = j1, gd.segs[1].joint_end = j0;
    expect_error(&gd.def, "do not chain through a joint");
    gd.segs[1].joint_start = j0, gd.segs[1].joint_end = j1;
    gd.segs[1].rod = 99;
    expect_error(&gd.def, "segments of rod 0 are not consecutive");
    gd.segs[1].rod = gd.segs[0].rod;
    /* A rest polyline must start and end at the segment's end points. */
    double bad[6] = {0, 0, 0, 5, 5, 5};
    gd.segs[1].npoints = 2, gd.segs[1].points = bad;
    expect_error(&gd.def, "does not start and end at its end points");
    gd.segs[1].npoints = 0, gd.segs[1].points = NULL;
    gd.pos[0] = NAN;
    expect_error(&gd.def, "NaN");
    grid_free(&gd);

    /* A joint with a single rod, and two parallel rods at a joint. */
    double p1[3] = {0, 0, 0};
    cs_linkage_segment_def u[4];
    for (int k = 0; k < 4; ++k) {
        u[k] = cs_linkage_segment_def_default();
        u[k].props = pr, u[k].rod = k / 2;
        if (k % 2 == 0) u[k].joint_end = 0, v3_set(u[k].free_start, -1, 0, 0);
        else u[k].joint_start = 0, v3_set(u[k].free_end, 1, 0, 0);
    }
    cs_linkage_def d1 = cs_linkage_def_default();
    d1.njoints = 1, d1.joint_positions = p1, d1.nsegments = 2, d1.segments = u;
    expect_error(&d1, "joint 0 joins only rod 0");
    d1.nsegments = 4;
    expect_error(&d1, "are parallel");
    v3_set(u[2].free_start, 0, -1, 0), v3_set(u[3].free_end, 0, 1, 0);
    cs_linkage *cross = cs_linkage_create(&d1, NULL);
    assert_non_null(cross);
    cs_linkage_destroy(&cross);
}

int test_linkage_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linkage_gradient_hessian_plain),
        cmocka_unit_test(linkage_snapshot_restores_exactly),
        cmocka_unit_test(linkage_retraction_second_order),
        cmocka_unit_test(linkage_fused_gradient_hessian),
        cmocka_unit_test(linkage_gradient_hessian_average_angle),
        cmocka_unit_test(linkage_gradient_hessian_rod_ends_subset_actuated),
        cmocka_unit_test(linkage_gradient_hessian_two_threads),
        cmocka_unit_test(linkage_threads_identical),
        cmocka_unit_test(linkage_threads_on_kit_threads),
        cmocka_unit_test(linkage_torque_matches_plain_gradient),
        cmocka_unit_test(linkage_flat_grid_pantograph),
        cmocka_unit_test(linkage_curved_newton_converges),
        cmocka_unit_test(linkage_average_angle_sparsity),
        cmocka_unit_test(linkage_gradient_hessian_attraction),
        cmocka_unit_test(linkage_attraction_replaces_pin),
        cmocka_unit_test(linkage_invalid_definitions),
    };
    return cmocka_run_group_tests_name("linkage", tests, NULL, NULL);
}
