/* Closed rods in linkages: two concentric closed rings crossed by radial rods (every ring a chain
 * of segments whose last joint_end is its first joint_start); its variables, zero energy and
 * gradient at rest, central finite differences of the gradient and Hessian at a perturbed state,
 * the rest shape continuous across the closing joint, a ring's exported beam closing at its first
 * joint, exactly six zero modes (the rigid motions), and chains that close inconsistently. */
#include "test_util.h"
#include "fd_check.h"
#include "linkage_net.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/linkage.h"
#include "cshell/linkage_modes.h"
#include "cshell/deployed_export.h"
#include "cshell/section.h"
#include "geom/vec3.h"

/* Two rings of radii r0 < r1 through M joints each (ring i, spoke k at angle 2π k / M + i skew),
 * the rings' rest curves circular arcs between their joints (9 points each), spokes straight
 * through their two joints from a free end inside the inner ring to a free end outside the outer
 * one. Rings are rods 0 and 1, spoke k is rod 2 + k. */
typedef struct ring_data {
    cs_linkage_def def;
    double pos[3 * 2 * 16];
    double pts[3 * 9 * 2 * 16];
    cs_linkage_segment_def segs[2 * 16 + 3 * 16];
} ring_data;

enum { RING_ARC_POINTS = 9 };

static int64_t ring_joint(int M, int ring, int k) { return (int64_t)ring * M + (k % M); }

static void ring_build(int M, int64_t N, double skew, ring_data *d)
{
    assert_true(M >= 3 && M <= 16);
    const double r[2] = {1.0, 1.6};
    const cs_rod_edge_props pr = {50.0, {0.02, 0.0, 0.3}, 0.015, 1.0};
    for (int i = 0; i < 2; ++i)
        for (int k = 0; k < M; ++k) {
            double th = 2 * CS_PI * k / M + i * skew;
            v3_set(d->pos + 3 * ring_joint(M, i, k), r[i] * cos(th), r[i] * sin(th), 0);
        }
    int ns = 0;
    for (int i = 0; i < 2; ++i)
        for (int k = 0; k < M; ++k) {
            cs_linkage_segment_def s = cs_linkage_segment_def_default();
            s.joint_start = ring_joint(M, i, k), s.joint_end = ring_joint(M, i, k + 1);
            s.props = pr, s.rod = i;
            double *p = d->pts + 3 * RING_ARC_POINTS * (i * M + k);
            for (int a = 0; a < RING_ARC_POINTS; ++a) {
                double th = 2 * CS_PI * (k + a / (RING_ARC_POINTS - 1.0)) / M + i * skew;
                v3_set(p + 3 * a, r[i] * cos(th), r[i] * sin(th), 0);
            }
            /* the arc's last point exactly on the joint (angle 2π ≡ 0 for the closing segment) */
            v3_copy(d->pos + 3 * s.joint_end, p + 3 * (RING_ARC_POINTS - 1));
            s.npoints = RING_ARC_POINTS, s.points = p;
            d->segs[ns++] = s;
        }
    for (int k = 0; k < M; ++k) {
        const double *a = d->pos + 3 * ring_joint(M, 0, k), *b = d->pos + 3 * ring_joint(M, 1, k);
        double u[3];
        v3_sub(b, a, u);
        for (int e = 0; e < 3; ++e) {
            cs_linkage_segment_def s = cs_linkage_segment_def_default();
            s.joint_start = e == 0 ? -1 : ring_joint(M, e - 1, k);
            s.joint_end = e == 2 ? -1 : ring_joint(M, e, k);
            v3_axpy(a, -0.5, u, s.free_start), v3_axpy(b, 0.5, u, s.free_end);
            s.props = pr, s.rod = 2 + k;
            d->segs[ns++] = s;
        }
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 2 * M, def.joint_positions = d->pos;
    def.nsegments = ns, def.segments = d->segs, def.edges_per_segment = N;
    d->def = def;
}

static cs_linkage *ring_linkage(const ring_data *d)
{
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&d->def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    return lk;
}

/* Variables: 9 per joint; a ring segment (both ends at joints) keeps N − 3 inner vertices and N − 2
 * material angles, a spoke's end segment (one free end) N − 1 vertices and N − 1 angles, a spoke's
 * middle segment like a ring segment. Zero energy and gradient at rest; both rings in one family. */
static void closed_ring_variables_rest(void **state)
{
    (void)state;
    const int M = 6;
    const int64_t N = 7;
    ring_data *d = cs_malloc(sizeof *d);
    ring_build(M, N, 0, d);
    cs_linkage *lk = ring_linkage(d);
    int64_t inner = 3 * (N - 3) + (N - 2), end = 3 * (N - 1) + (N - 1);
    int64_t expect = 9 * 2 * M + 2 * M * inner + M * (2 * end + inner);
    printf("    %lld joints, %lld segments, %lld rods, %lld variables (expected %lld)\n",
           (long long)cs_linkage_njoints(lk), (long long)cs_linkage_nsegments(lk), (long long)cs_linkage_nrods(lk),
           (long long)cs_linkage_nvars(lk), (long long)expect);
    assert_int_equal(cs_linkage_nrods(lk), 2 + M);
    assert_int_equal(cs_linkage_nvars(lk), expect);
    cs_linkage_segment_info a, b, c;
    cs_linkage_segment(lk, 0, &a), cs_linkage_segment(lk, M - 1, &b), cs_linkage_segment(lk, M, &c);
    assert_int_equal(a.rod, 0), assert_int_equal(b.rod, 0), assert_int_equal(c.rod, 1);
    assert_int_equal(b.joint_end, a.joint_start);
    assert_int_equal(a.family, c.family);
    for (int64_t s = 2 * M; s < cs_linkage_nsegments(lk); ++s) {
        cs_linkage_segment(lk, s, &c);
        assert_int_equal(c.family, 1 - a.family);
    }
    int64_t n = cs_linkage_nvars(lk);
    double *g = cs_malloc(sizeof(double) * (size_t)n);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    assert_int_equal(cs_linkage_gradient(lk, cs_linkage_state(lk), g, NULL), CS_OK);
    double gmax = 0;
    for (int64_t i = 0; i < n; ++i) gmax = fmax(gmax, fabs(g[i]));
    printf("    energy at rest %.3e J, max |gradient| %.3e (tol 1e-12 J, 1e-10)\n", e, gmax);
    assert_true(e <= 1e-12 && gmax <= 1e-10);
    /* The closing joint is like the others: its rest joint edge is shared (the last segment's last
     * rest edge equals the first segment's first), and its rest curvatures are those of a joint
     * inside the ring (rotational symmetry of the layout). */
    const cs_rod *r0 = cs_linkage_segment_rod(lk, 0), *rl = cs_linkage_segment_rod(lk, M - 1);
    const cs_rod *r1 = cs_linkage_segment_rod(lk, 1);
    double lo = cs_rod_rest_lengths(r0)[0], ll = cs_rod_rest_lengths(rl)[N - 1];
    double k0 = cs_rod_rest_curvatures(r0)[0], kl = cs_rod_rest_curvatures(rl)[2 * (N - 2)];
    double k1 = cs_rod_rest_curvatures(r1)[0];
    printf("    closing joint: rest joint edge %.17g vs %.17g, curvature past it %.17g vs %.17g inside\n", lo, ll, k0, k1);
    assert_true(fabs(lo - ll) <= 1e-14 * lo);
    assert_true(fabs(k0 - k1) <= 1e-12 * fabs(k1) && fabs(kl - cs_rod_rest_curvatures(r1)[2 * (N - 2)]) <= 1e-12 * fabs(k1));
    /* as a deployed beam (CAD exports) a ring's centreline closes at its first joint: no overlap */
    cs_section_def sdef = cs_section_def_default();
    cs_section *sec = cs_section_create(&sdef, NULL);
    assert_non_null(sec);
    cs_deployed dep;
    if (cs_deployed_from_linkage(lk, sec, NULL, &dep, NULL) != CS_OK) fail_msg("deployed export failed");
    for (int64_t b = 0; b < dep.nbeams; ++b) {
        const cs_deployed_beam *bm = &dep.beams[b];
        if (bm->rod > 1) continue;
        const double *p0 = bm->points, *p1 = bm->points + 3 * (bm->count - 1), *j = d->pos + 3 * ring_joint(M, (int)bm->rod, 0);
        double gap[3], at[3];
        v3_sub(p1, p0, gap), v3_sub(p0, j, at);
        printf("    beam %s: %lld points, ends %.3e apart, %.3e from joint %lld\n", bm->name, (long long)bm->count,
               v3_norm(gap), v3_norm(at), (long long)ring_joint(M, (int)bm->rod, 0));
        assert_true(v3_norm(gap) == 0 && v3_norm(at) < 1e-12);
        assert_int_equal(bm->count, M * N + 1); /* N + 1 per segment, each joint edge once plus its midpoint */
    }
    cs_deployed_free(&dep);
    cs_section_destroy(&sec);
    cs_free(g);
    cs_linkage_destroy(&lk);
    cs_free(d);
}

/* Central differences of the energy's gradient and Hessian at a perturbed, accepted state. */
static void closed_ring_gradient_hessian(void **state)
{
    (void)state;
    ring_data *d = cs_malloc(sizeof *d);
    ring_build(4, 5, 0.2, d);
    cs_linkage *lk = ring_linkage(d);
    /* off the rest state (joints, segments' own variables), then the opening angles and joint-edge lengths */
    double *q = cs_test_net_perturbed(lk, 31u);
    cs_test_rng rng = {32u};
    int64_t n = cs_linkage_nvars(lk);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        double *v = q + cs_linkage_joint_var(lk, j);
        v[CS_LINKAGE_ALPHA] += cs_test_uniform(&rng, -0.1, 0.1);
        v[CS_LINKAGE_LEN_A] *= cs_test_uniform(&rng, 0.9, 1.1);
        v[CS_LINKAGE_LEN_B] *= cs_test_uniform(&rng, 0.9, 1.1);
    }
    cs_error err;
    if (cs_linkage_set_state(lk, q, &err) != CS_OK) fail_msg("%s", err.message);
    cs_rod_energy_terms t;
    double e = cs_linkage_energy(lk, q, &t);
    printf("    %lld variables, energy %.6e (stretch %.3e bend %.3e twist %.3e)\n", (long long)n, e, t.stretch, t.bend,
           t.twist);
    assert_true(t.stretch > 0 && t.bend > 0 && t.twist > 0);
    cs_test_fd_def fd = cs_test_fd_def_default();
    fd.tol_energy2 = 1e-5;
    cs_test_fd_expect_linkage(lk, q, &fd, 7, "closed rings");
    cs_free(q);
    cs_linkage_destroy(&lk);
    cs_free(d);
}

/* Free in space (no pin, plain opening angles) the closed rings at rest have exactly six zero
 * modes, the rigid motions (a rigid rotation costs no energy, to second order, as a translation):
 * with skewed spokes the rings make the net rigid in its plane, so no deployment mode (radial
 * spokes would let the rings turn against each other to first order). With joint 0 pinned: none. */
static void closed_ring_rigid_motion_zero_modes(void **state)
{
    (void)state;
    enum { NEV = 8 };
    for (int pin = 0; pin < 2; ++pin) {
        ring_data *d = cs_malloc(sizeof *d);
        ring_build(6, 6, 0.3, d);
        d->def.pin_joint = pin ? 0 : -1;
        cs_linkage *lk = ring_linkage(d);
        cs_linkage_modes_def md = cs_linkage_modes_def_default();
        double vals[NEV];
        cs_eigen_report rep;
        cs_error err;
        if (cs_linkage_lowest_modes(lk, &md, NEV, vals, NULL, &rep, &err) != CS_OK) fail_msg("%s", err.message);
        int z = pin ? 0 : 6, below = 0;
        for (int k = 0; k < NEV; ++k) below += fabs(vals[k]) <= 1e-10 * vals[z];
        printf("    %s: lambda %.3e .. %.3e | first elastic %.6e (%d below 1e-10 of it, expected %d)\n",
               pin ? "joint 0 pinned" : "free", vals[0], z > 0 ? vals[z - 1] : NAN, vals[z], below, z);
        assert_true(vals[z] > 0);
        assert_int_equal(below, z);
        cs_linkage_destroy(&lk);
        cs_free(d);
    }
}

/* A chain may close only onto its own first joint: a ring whose last segment returns to a joint in
 * its middle, or a one-segment loop, is refused. */
static void closed_ring_inconsistent_chains(void **state)
{
    (void)state;
    const int M = 4;
    ring_data *d = cs_malloc(sizeof *d);
    ring_build(M, 5, 0, d);
    /* the inner ring's last segment closes onto joint 1 instead of joint 0 (the arc's end moved too) */
    cs_linkage_segment_def *last = &d->segs[M - 1];
    last->joint_end = ring_joint(M, 0, 1);
    double *p = d->pts + 3 * RING_ARC_POINTS * (M - 1);
    v3_copy(d->pos + 3 * last->joint_end, p + 3 * (RING_ARC_POINTS - 1));
    cs_test_expect_linkage_error(&d->def, "passes through joint 1 twice");
    last->joint_end = ring_joint(M, 0, 0);
    v3_copy(d->pos, p + 3 * (RING_ARC_POINTS - 1));
    cs_linkage *lk = ring_linkage(d);
    cs_linkage_destroy(&lk);
    /* a closed rod of one segment (a loop through one joint) */
    d->segs[0].joint_end = d->segs[0].joint_start;
    cs_test_expect_linkage_error(&d->def, "segment 0 starts and ends at joint 0");
    cs_free(d);
}

int test_closed_linkage_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(closed_ring_variables_rest),
        cmocka_unit_test(closed_ring_gradient_hessian),
        cmocka_unit_test(closed_ring_rigid_motion_zero_modes),
        cmocka_unit_test(closed_ring_inconsistent_chains),
    };
    return cmocka_run_group_tests_name("closed_linkage", tests, NULL, NULL);
}
