/* Cables on a linkage (cshell/linkage_cables.h): derivatives against central differences (taut and
 * slack), the mixed derivatives in the rest lengths and the shortening, validation, and deployment
 * by cable shortening (cshell/deploy.h, cs_linkage_deploy_cables). */
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/linkage_cables.h"
#include "cshell/linkage_format.h"
#include "cshell/newton.h"
#include "fd_check.h"
#include "linkage_net.h"
#include "test_util.h"

static cs_cable_end joint_end(int64_t j)
{
    cs_cable_end e = {CS_CABLE_JOINT, j, 0, 0, {0, 0, 0}};
    return e;
}

static cs_cable_end vertex_end(int64_t s, int64_t v)
{
    cs_cable_end e = {CS_CABLE_VERTEX, 0, s, v, {0, 0, 0}};
    return e;
}

static cs_cable_end anchor_end(double x, double y, double z)
{
    cs_cable_end e = {CS_CABLE_ANCHOR, 0, 0, 0, {x, y, z}};
    return e;
}

static cs_linkage_cable_def cable(cs_cable_end a, cs_cable_end b, double ea, double rest)
{
    cs_linkage_cable_def c = cs_linkage_cable_def_default();
    c.from = a, c.to = b, c.stiffness = ea, c.rest_length = rest;
    return c;
}

/* Three taut cables (joint to joint, free rod vertex to joint, free rod vertex to an anchor), a
 * slack one threaded over a joint, and a taut one threaded over a joint and a free rod vertex to
 * an anchor, on the perturbed rhombic net; their rest lengths fractions of the spans. */
enum { NET_CABLES = 5 };
static void set_net_cables(cs_linkage *lk, const double *q, double ea, double taut, double slack)
{
    const cs_cable_end over_centre[1] = {joint_end(4)}, over_two[2] = {joint_end(4), vertex_end(5, 2)};
    cs_linkage_cable_def c[NET_CABLES] = {cable(joint_end(0), joint_end(8), ea, NAN),
                                          cable(vertex_end(1, 3), joint_end(6), ea, NAN),
                                          cable(anchor_end(0.5, -0.4, 0.6), vertex_end(4, 2), ea, NAN),
                                          cable(joint_end(2), joint_end(6), ea, NAN),
                                          cable(joint_end(0), anchor_end(0.3, 0.9, 0.4), ea, NAN)};
    c[3].nvia = 1, c[3].via = over_centre;
    c[4].nvia = 2, c[4].via = over_two;
    cs_error err;
    assert_int_equal(cs_linkage_set_cables(lk, NET_CABLES, c, &err), CS_OK);
    double span[NET_CABLES];
    cs_linkage_cable_spans(lk, q, span);
    for (int k = 0; k < NET_CABLES; ++k) c[k].rest_length = span[k] * (k == 3 ? slack : taut);
    if (cs_linkage_set_cables(lk, NET_CABLES, c, &err) != CS_OK) fail_msg("cs_linkage_set_cables: %s", err.message);
}

/* Gradient and Hessian with taut and slack cables against central differences; the cables' energy
 * dominates the elastic one, so an error in their terms would show. */
static void cables_derivatives(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_net_perturbed(lk, 17u);
    double e0 = cs_linkage_energy(lk, q, NULL);
    set_net_cables(lk, q, 50.0, 0.9, 1.1);
    double t[NET_CABLES], ec = cs_linkage_cable_energy(lk, q), e = cs_linkage_energy(lk, q, NULL);
    cs_linkage_cable_tensions(lk, q, t);
    printf("    elastic energy %.6e, cables %.6e; tensions %.4g %.4g %.4g %.4g %.4g N\n", e0, ec, t[0], t[1], t[2], t[3],
           t[4]);
    assert_true(ec > e0);
    assert_true(fabs(e - e0 - ec) <= 1e-12 * e);
    assert_true(t[0] > 0 && t[1] > 0 && t[2] > 0 && t[4] > 0);
    assert_true(t[3] == 0.0);
    cs_test_fd_def d = cs_test_fd_def_default();
    cs_test_fd_expect_linkage(lk, q, &d, 3, "net with cables");
    /* all slack: exactly the elastic energy and gradient */
    set_net_cables(lk, q, 50.0, 1.05, 1.1);
    assert_true(cs_linkage_energy(lk, q, NULL) == e0);
    cs_free(q);
    cs_linkage_destroy(&lk);
}

/* ∂E/∂L_c, ∂E/∂s and ∂²E/∂q∂s against central differences in the rest lengths and the shortening. */
static void cables_mixed_derivatives(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_net_perturbed(lk, 29u);
    set_net_cables(lk, q, 50.0, 0.95, 1.1);
    int64_t n = cs_linkage_nvars(lk);
    cs_error err;
    const double s0 = 0.03, h = 1e-6;
    assert_int_equal(cs_linkage_set_cable_shortening(lk, s0, &err), CS_OK);
    double *col = cs_malloc(sizeof(double) * (size_t)n), *fd = cs_malloc(sizeof(double) * (size_t)n);
    double *gp = cs_malloc(sizeof(double) * (size_t)n);
    cs_linkage_cable_mixed(lk, q, col);
    double f = cs_linkage_cable_shortening_force(lk, q);
    assert_int_equal(cs_linkage_set_cable_shortening(lk, s0 + h, &err), CS_OK);
    double ep = cs_linkage_energy(lk, q, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q, gp, &err), CS_OK);
    assert_int_equal(cs_linkage_set_cable_shortening(lk, s0 - h, &err), CS_OK);
    double em = cs_linkage_energy(lk, q, NULL);
    assert_int_equal(cs_linkage_gradient(lk, q, fd, &err), CS_OK);
    for (int64_t i = 0; i < n; ++i) fd[i] = (gp[i] - fd[i]) / (2 * h);
    double fdf = (ep - em) / (2 * h);
    printf("    dE/ds %.9e, differences %.9e\n", f, fdf);
    CS_CHECK_REL("dE/ds vs central differences", fabs(f - fdf) / fabs(fdf), 1e-8);
    CS_CHECK_REL("d2E/dq ds vs differences of the gradient", cs_test_rel_err(col, fd, (size_t)n, 1e-12), 1e-9);
    /* ∂E/∂L_c one cable at a time, through its L̂ (L = (1 − s) L̂) */
    assert_int_equal(cs_linkage_set_cable_shortening(lk, s0, &err), CS_OK);
    cs_linkage_cable_def c[NET_CABLES];
    cs_linkage_cables_get(lk, NET_CABLES, c);
    cs_cable_end via[NET_CABLES][2]; /* the linkage's via arrays change with the cables: copies */
    for (int k = 0; k < NET_CABLES; ++k) {
        if (c[k].nvia > 0) memcpy(via[k], c[k].via, sizeof(cs_cable_end) * (size_t)c[k].nvia);
        c[k].via = via[k];
    }
    double gL[NET_CABLES], fdL[NET_CABLES];
    cs_linkage_cable_length_gradient(lk, q, gL);
    for (int k = 0; k < NET_CABLES; ++k) {
        double L = c[k].rest_length, dh = 1e-7 * L, e2[2];
        for (int side = 0; side < 2; ++side) {
            cs_linkage_cable_def cc[NET_CABLES];
            memcpy(cc, c, sizeof cc);
            cc[k].rest_length = L + (side ? -dh : dh);
            assert_int_equal(cs_linkage_set_cables(lk, NET_CABLES, cc, &err), CS_OK);
            assert_int_equal(cs_linkage_set_cable_shortening(lk, s0, &err), CS_OK);
            e2[side] = cs_linkage_cable_energy(lk, q);
        }
        fdL[k] = (e2[0] - e2[1]) / (2 * dh * (1 - s0));
    }
    printf("    dE/dL %.6g %.6g %.6g %.6g %.6g N\n", gL[0], gL[1], gL[2], gL[3], gL[4]);
    assert_true(gL[3] == 0.0 && fdL[3] == 0.0 && gL[4] != 0.0);
    CS_CHECK_REL("dE/dL_c vs central differences", cs_test_rel_err(gL, fdL, NET_CABLES, 1e-12), 1e-8);
    cs_free(col), cs_free(fd), cs_free(gp), cs_free(q);
    cs_linkage_destroy(&lk);
}

/* Refused cables name the cable and the field, and change nothing. */
static void cables_invalid(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    cs_linkage_cable_def ok = cable(joint_end(0), joint_end(8), 1.0, NAN);
    cs_error err;
    assert_int_equal(cs_linkage_set_cables(lk, 1, &ok, &err), CS_OK);
    const struct {
        cs_linkage_cable_def c;
        const char *msg;
    } bad[] = {
        {cable(joint_end(0), joint_end(99), 1.0, NAN), "cable 0: to: joint 99 out of range"},
        {cable(vertex_end(1, 0), joint_end(3), 1.0, NAN), "cable 0: from: vertex 0 of segment 1 is on a joint edge"},
        {cable(vertex_end(77, 2), joint_end(3), 1.0, NAN), "cable 0: from: segment 77 out of range"},
        {cable(vertex_end(1, 40), joint_end(3), 1.0, NAN), "cable 0: from: vertex 40 out of range"},
        {cable(anchor_end(0, 0, 1), anchor_end(1, 0, 0), 1.0, NAN), "cable 0: both ends are anchors"},
        {cable(anchor_end(0, NAN, 1), joint_end(3), 1.0, NAN), "cable 0: from: anchor is not finite"},
        {cable(joint_end(4), joint_end(4), 1.0, NAN), "cable 0: from and to are the same point"},
        {cable(joint_end(0), joint_end(8), 0.0, NAN), "cable 0: stiffness must be finite and > 0"},
        {cable(joint_end(0), joint_end(8), INFINITY, NAN), "cable 0: stiffness must be finite and > 0"},
        {cable(joint_end(0), joint_end(8), 1.0, 0.0), "cable 0: rest_length must be finite and > 0"},
        {cable(joint_end(0), joint_end(8), 1.0, -2.0), "cable 0: rest_length must be finite and > 0"},
        {cable(anchor_end(0, 0, 0), joint_end(0), 1.0, NAN), "cable 0: rest_length must be finite and > 0"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        assert_int_equal(cs_linkage_set_cables(lk, 1, &bad[k].c, &err), CS_ERR_INVALID);
        if (!strstr(err.message, bad[k].msg)) fail_msg("'%s' does not contain '%s'", err.message, bad[k].msg);
        assert_int_equal(cs_linkage_ncables(lk), 1);
    }
    /* threaded cables: the via point named by its index */
    const cs_cable_end via_bad[][2] = {{joint_end(4), joint_end(99)}, {joint_end(4), anchor_end(0, 0, 1)},
                                       {joint_end(4), joint_end(8)}, {joint_end(4), joint_end(4)},
                                       {joint_end(4), vertex_end(1, 0)}};
    const char *via_msg[] = {"cable 0: via[1]: joint 99 out of range",
                             "cable 0: via[1]: a via point must be a joint or a rod vertex",
                             "cable 0: to is the same point as via[1]", "cable 0: via[1] is the same point as via[0]",
                             "cable 0: via[1]: vertex 0 of segment 1 is on a joint edge"};
    for (size_t k = 0; k < sizeof via_bad / sizeof via_bad[0]; ++k) {
        cs_linkage_cable_def c = ok;
        c.nvia = 2, c.via = via_bad[k];
        assert_int_equal(cs_linkage_set_cables(lk, 1, &c, &err), CS_ERR_INVALID);
        if (!strstr(err.message, via_msg[k])) fail_msg("'%s' does not contain '%s'", err.message, via_msg[k]);
        assert_int_equal(cs_linkage_ncables(lk), 1);
    }
    assert_int_equal(cs_linkage_set_cable_shortening(lk, 1.0, &err), CS_ERR_INVALID);
    assert_int_equal(cs_linkage_set_cable_shortening(lk, -0.1, &err), CS_ERR_INVALID);
    /* cable actuation: a target outside [0, 1), then no cables */
    double *q = cs_test_state_copy(lk);
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = 2;
    assert_int_equal(cs_linkage_set_fixed(lk, cs_linkage_average_angle_index(lk), false, &err), CS_OK);
    const double targets[3] = {NAN, 1.0, -0.5};
    for (int k = 0; k < 3; ++k) {
        assert_int_equal(cs_linkage_deploy_cables(lk, q, targets[k], &def, NULL, &err), CS_ERR_INVALID);
        assert_non_null(strstr(err.message, "target shortening must be in [0, 1)"));
    }
    assert_int_equal(cs_linkage_set_cables(lk, 0, NULL, &err), CS_OK);
    assert_int_equal(cs_linkage_ncables(lk), 0);
    assert_int_equal(cs_linkage_set_cable_shortening(lk, 0.1, &err), CS_ERR_INVALID);
    assert_int_equal(cs_linkage_deploy_cables(lk, q, 0.1, &def, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "cable actuation without cables"));
    cs_free(q);
    cs_linkage_destroy(&lk);
}

/* The cables at every reported step, read from the linkage at the step's state (cshell/deploy.h). */
typedef struct cable_log {
    cs_linkage *lk;
    int n;
    double s[16], tension[16], force[16]; /* shortening, largest tension (N), dE/ds (J) */
} cable_log;

static bool log_cables(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)nsteps, (void)rec;
    cable_log *c = ctx;
    const double *q = cs_linkage_state(c->lk);
    c->s[step] = cs_linkage_cable_shortening(c->lk);
    c->tension[step] = cs_linkage_cable_max_tension(c->lk, q);
    c->force[step] = cs_linkage_ncables(c->lk) > 0 ? cs_linkage_cable_shortening_force(c->lk, q) : 0.0;
    c->n = step + 1;
    return true;
}

/* Joint positions of qa and qb: largest distance. */
static double joint_distance(const cs_linkage *lk, const double *qa, const double *qb)
{
    double d = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) {
            int64_t i = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c;
            d = fmax(d, fabs(qa[i] - qb[i]));
        }
    return d;
}

/* Span between joints a and b at q. */
static double joint_span(const cs_linkage *lk, const double *q, int64_t a, int64_t b)
{
    const double *pa = q + cs_linkage_joint_var(lk, a), *pb = q + cs_linkage_joint_var(lk, b);
    double d2 = 0;
    for (int c = 0; c < 3; ++c) d2 += (pa[c] - pb[c]) * (pa[c] - pb[c]);
    return sqrt(d2);
}

/* The polar net deployed by the average angle to target (fixed steps), q its state (cs_free it). */
static double *torque_deploy(double target, int K, cs_deploy_step *last)
{
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    cs_deploy_step *st = cs_malloc(sizeof *st * (size_t)K);
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.target_angle = target;
    cs_error err;
    cs_status s = cs_linkage_deploy(lk, q, &def, st, &err);
    if (s != CS_OK) fail_msg("torque deployment to %g: %s", target, err.message);
    *last = st[K - 1];
    cs_free(st);
    cs_linkage_destroy(&lk);
    return q;
}

/* Deployment by a cable (header note "Cable actuation" of cshell/deploy.h) against the torque-driven
 * deployment. A cable across the polar net's quadrilateral, joint (0, 2) to joint (2, 0), shortened
 * by 5% with ᾱ free, opens the net to some ᾱ_c; the torque-driven deployment to ᾱ_c reaches the same
 * state, up to the cable's pull on the structure beyond the mechanism (measured: 2.8e-6 m against a
 * joint motion of 0.15 m), and by virtual work along the path (the actuation's work τ dᾱ is the
 * cable's T dℓ) the cable's tension is the torque over the lever arm −dℓ/dᾱ of the path (central
 * differences of two torque-driven deployments; measured agreement 8e-7). */
static void cables_deploy_matches_torque(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk), *q0 = cs_test_state_copy(lk);
    int64_t ib = cs_linkage_average_angle_index(lk);
    const int64_t ja = cs_test_net_joint(&g, 0, 2), jb = cs_test_net_joint(&g, 2, 0);
    cs_linkage_cable_def c = cable(joint_end(ja), joint_end(jb), 1e3, NAN);
    cs_error err;
    assert_int_equal(cs_linkage_set_cables(lk, 1, &c, &err), CS_OK);
    enum { K = 10 };
    cs_deploy_step st[K];
    cable_log log = {lk, 0, {0}, {0}, {0}};
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.progress = log_cables, def.progress_ctx = &log;
    assert_int_equal(cs_linkage_deploy_cables(lk, q, 0.05, &def, st, &err), CS_ERR_INVALID); /* ᾱ still fixed */
    assert_non_null(strstr(err.message, "average angle free"));
    assert_int_equal(cs_linkage_set_fixed(lk, ib, false, &err), CS_OK);
    cs_status s = cs_linkage_deploy_cables(lk, q, 0.05, &def, st, &err);
    if (s != CS_OK) fail_msg("cable deployment: %s", err.message);
    assert_int_equal(log.n, K);
    for (int k = 0; k < K; k += 3)
        printf("    s %.4f: abar %.6f, energy %.6e J, tension %.6e N, dE/ds %.6e J, %d iterations\n", log.s[k],
               st[k].alpha_bar, st[k].energy, log.tension[k], log.force[k], st[k].iterations);
    for (int k = 0; k < K; ++k) {
        assert_true(st[k].stable && log.tension[k] > 0 && fabs(st[k].torque) < 1e-9);
        if (k > 0) assert_true(st[k].alpha_bar > st[k - 1].alpha_bar && log.tension[k] > log.tension[k - 1]);
    }
    assert_true(log.s[K - 1] == 0.05 && cs_linkage_cable_shortening(lk) == 0.05);
    double ac = q[ib], T = log.tension[K - 1], h = 1e-4;
    cs_deploy_step rt, rp, rm;
    double *qt = torque_deploy(ac, K, &rt), *qp = torque_deploy(ac + h, K, &rp), *qm = torque_deploy(ac - h, K, &rm);
    double lever = -(joint_span(lk, qp, ja, jb) - joint_span(lk, qm, ja, jb)) / (2 * h);
    double dev = joint_distance(lk, q, qt), move = joint_distance(lk, q, q0);
    printf("    abar %.9f: torque %.9e N m, lever arm %.9e m, torque / lever %.9e N; cable tension %.9e N\n", ac,
           rt.torque, lever, rt.torque / lever, T);
    printf("    joints: cable vs torque state %.3e m, motion from flat %.3e m\n", dev, move);
    CS_CHECK_REL("cable tension vs torque / lever arm", fabs(T - rt.torque / lever) / T, 3e-6);
    CS_CHECK_REL("cable state vs torque state (joints, rel. to motion)", dev / move, 1e-4);
    cs_free(q), cs_free(q0), cs_free(qt), cs_free(qp), cs_free(qm);
    cs_linkage_destroy(&lk);
}

/* A slack cable (rest length 1.5 times its span) carries no force and changes nothing: the torque-
 * driven deployment with it is the one without (to round-off), and shortening it by 20% (still slack)
 * leaves the flat state where it is. */
static void cables_slack_changes_nothing(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    enum { K = 6 };
    cs_deploy_step st[2][K];
    double *q[2];
    cs_linkage *lk[2];
    cable_log log = {NULL, 0, {0}, {0}, {0}};
    cs_error err;
    for (int r = 0; r < 2; ++r) {
        lk[r] = log.lk = cs_test_net_linkage(&g);
        q[r] = cs_test_state_copy(lk[r]);
        if (r == 1) {
            cs_linkage_cable_def c = cable(joint_end(cs_test_net_joint(&g, 0, 2)), joint_end(cs_test_net_joint(&g, 2, 0)), 1e3, NAN);
            double span;
            assert_int_equal(cs_linkage_set_cables(lk[r], 1, &c, &err), CS_OK);
            cs_linkage_cable_spans(lk[r], q[r], &span);
            c.rest_length = 1.5 * span;
            assert_int_equal(cs_linkage_set_cables(lk[r], 1, &c, &err), CS_OK);
        }
        cs_deploy_def def = cs_deploy_def_default();
        def.steps = K, def.delta_angle = -0.2, def.progress = log_cables, def.progress_ctx = &log;
        assert_int_equal(cs_linkage_deploy(lk[r], q[r], &def, st[r], &err), CS_OK);
    }
    double de = 0, dt = 0;
    for (int k = 0; k < K; ++k) {
        assert_true(log.tension[k] == 0.0 && log.force[k] == 0.0); /* the run with the cable */
        de = fmax(de, fabs(st[0][k].energy - st[1][k].energy) / st[0][k].energy);
    }
    /* the intermediate states are converged to the steps' tolerance, the last one polished */
    dt = fabs(st[0][K - 1].torque - st[1][K - 1].torque) / fabs(st[0][K - 1].torque);
    double dq = joint_distance(lk[0], q[0], q[1]);
    /* not bitwise: the cable's block in the Hessian pattern changes the factorization's ordering */
    printf("    torque-driven with and without the slack cable: energies %.2e, final torques %.2e apart (relative), "
           "joints %.2e m\n", de, dt, dq);
    CS_CHECK_REL("slack cable: energies", de, 1e-11);
    /* the torque ∂E/∂ᾱ couples to the stiff modes: the polished states' round-off-level differences
     * (joints below 1e-10 m apart, asserted) move it by up to about 1e-9 (measured 1.6e-10 and, with
     * the correctors' damped steps taking another path through the branch switch, 1.45e-9) */
    CS_CHECK_REL("slack cable: final torques", dt, 1e-8);
    assert_true(dq <= 1e-10);
    /* cable-driven from flat: the cable stays slack, nothing moves */
    cs_linkage_destroy(&lk[0]);
    lk[0] = cs_test_net_linkage(&g);
    cs_free(q[0]);
    q[0] = cs_test_state_copy(lk[0]);
    double *qs = cs_test_state_copy(lk[0]);
    cs_linkage_cable_def c = cable(joint_end(cs_test_net_joint(&g, 0, 2)), joint_end(cs_test_net_joint(&g, 2, 0)), 1e3, 4.0);
    assert_int_equal(cs_linkage_set_cables(lk[0], 1, &c, &err), CS_OK);
    assert_int_equal(cs_linkage_set_fixed(lk[0], cs_linkage_average_angle_index(lk[0]), false, &err), CS_OK);
    cs_deploy_def def = cs_deploy_def_default();
    log.lk = lk[0];
    def.steps = 3, def.progress = log_cables, def.progress_ctx = &log;
    assert_int_equal(cs_linkage_deploy_cables(lk[0], q[0], 0.2, &def, st[0], &err), CS_OK);
    double span;
    cs_linkage_cable_spans(lk[0], q[0], &span);
    printf("    cable-driven, slack (span %.6f m, rest length %.6f m): energy %.3e J, joints moved %.3e m\n", span,
           0.8 * 4.0, st[0][2].energy, joint_distance(lk[0], q[0], qs));
    /* round-off only */
    for (int k = 0; k < 3; ++k) assert_true(log.tension[k] == 0.0 && st[0][k].energy <= 1e-20);
    assert_true(log.s[2] == 0.2);
    assert_true(joint_distance(lk[0], q[0], qs) <= 1e-12);
    cs_free(qs);
    for (int r = 0; r < 2; ++r) cs_free(q[r]), cs_linkage_destroy(&lk[r]);
}

/* An extrinsic cable pulls the tip of a cantilever (the cross's +x arm, its joint clamped) towards an
 * anchor 1000 arm lengths below it: a tip load P = T, the cable's tension, almost exactly along −z,
 * whose deflection is Euler–Bernoulli's δ = P L³ / (3 E I) (Gere & Timoshenko, Mechanics of
 * Materials, Table G-1, case 4); the tension comes from shortening the cable by s = P / (EA + P). */
static void cables_cantilever_tip(void **state)
{
    (void)state;
    double L = 1.0, EI = 2.0, P = 1e-4, D = 1000.0, EA = 1.0;
    cs_linkage *lk = cs_test_cross(L, EI, 1e6, 0, 40);
    int64_t tip = cs_rod_nvertices(cs_linkage_segment_rod(lk, 1)) - 1;
    const double *x0 = cs_linkage_segment_state(lk, 1);
    cs_linkage_cable_def c = cable(vertex_end(1, tip), anchor_end(x0[3 * tip], 0, -D), EA, NAN);
    cs_error err;
    assert_int_equal(cs_linkage_set_cables(lk, 1, &c, &err), CS_OK);
    assert_int_equal(cs_linkage_set_cable_shortening(lk, P / (EA + P), &err), CS_OK);
    bool *fixed = cs_test_clamp_joint(lk);
    cs_model m = cs_linkage_model(lk);
    cs_newton *s = cs_newton_create(&m, fixed, NULL, &err);
    assert_non_null(s);
    double *q = cs_test_state_copy(lk);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, q, &rep, &err), CS_OK);
    assert_true(rep.stable);
    const double *x = cs_linkage_segment_state(lk, 1);
    double T, delta = -x[3 * tip + 2], arm = x[3 * tip];
    cs_linkage_cable_tensions(lk, q, &T);
    double exact = T * arm * arm * arm / (3 * EI);
    printf("    tension %.9e N, tip deflection %.9e m, T L^3 / 3EI %.9e m (arm %.6f m)\n", T, delta, exact, arm);
    assert_true(fabs(T - P) <= 0.01 * P);
    CS_CHECK_REL("cable-pulled tip deflection vs T L^3 / 3EI", fabs(delta - exact) / exact, 3e-4);
    cs_newton_destroy(&s);
    cs_free(q), cs_free(fixed);
    cs_linkage_destroy(&lk);
}

/* Tension continuity: a cable from an anchor over the tips of the cross's two clamped arms (rod A's
 * +x arm and rod B's +y arm: free rod vertices) to another anchor, sliding over them, at its
 * equilibrium acts as three straight cables of the same EA whose rest lengths split its own in
 * proportion to its pieces' lengths there (each then has the threaded cable's tension): the state
 * is an equilibrium of the three-cable linkage too. With the split of the rest length at set time
 * instead (pieces that cannot slide) the equilibrium differs: the cable slid over the tips. */
static void cables_threaded_equal_tension(void **state)
{
    (void)state;
    double L = 1.0, EI = 0.05, EA = 1.0;
    cs_linkage *lk = cs_test_cross(L, EI, 1e6, 0, 40);
    int64_t tip = cs_rod_nvertices(cs_linkage_segment_rod(lk, 1)) - 1;
    const cs_cable_end tips[2] = {vertex_end(1, tip), vertex_end(3, tip)};
    cs_linkage_cable_def c = cable(anchor_end(1.6, -0.5, -0.4), anchor_end(-0.3, 1.2, -0.9), EA, NAN);
    c.nvia = 2, c.via = tips;
    cs_error err;
    if (cs_linkage_set_cables(lk, 1, &c, &err) != CS_OK) fail_msg("%s", err.message);
    double *q = cs_test_state_copy(lk);
    const double *anchors[2] = {c.from.point, c.to.point};
    /* the three pieces' lengths at q: anchor – tip A – tip B – anchor */
    double piece[2][3];
    for (int pass = 0; pass < 2; ++pass) {
        const double *xa = cs_linkage_segment_state(lk, 1), *xb = cs_linkage_segment_state(lk, 3);
        const double *pts[4] = {anchors[0], xa + 3 * tip, xb + 3 * tip, anchors[1]};
        for (int k = 0; k < 3; ++k) {
            double d2 = 0;
            for (int a = 0; a < 3; ++a) d2 += (pts[k + 1][a] - pts[k][a]) * (pts[k + 1][a] - pts[k][a]);
            piece[pass][k] = sqrt(d2);
        }
        if (pass == 1) break;
        assert_int_equal(cs_linkage_set_cable_shortening(lk, 0.02, &err), CS_OK);
        bool *fixed = cs_test_clamp_joint(lk);
        cs_model m = cs_linkage_model(lk);
        cs_newton *s = cs_newton_create(&m, fixed, NULL, &err);
        assert_non_null(s);
        cs_newton_report rep;
        cs_status st = cs_newton_solve(s, q, &rep, &err);
        if (st != CS_OK) fail_msg("threaded cable's equilibrium: %s (%d iterations)", err.message, rep.iterations);
        assert_true(rep.stable);
        cs_newton_destroy(&s);
        cs_free(fixed);
    }
    double T, ell, Lc;
    cs_linkage_cable_tensions(lk, q, &T);
    cs_linkage_cable_spans(lk, q, &ell);
    cs_linkage_cable_rest_lengths(lk, &Lc);
    double slide = piece[1][0] / ell - piece[0][0] / (piece[0][0] + piece[0][1] + piece[0][2]);
    printf("    tension %.9e N, span %.9f m, first piece's share moved by %.3e\n", T, ell, slide);
    assert_true(T > 1e-3 && fabs(slide) > 1e-3);
    /* the three straight cables, free of each other; the threaded one's rest length split at q */
    cs_linkage_cable_def three[3] = {cable(c.from, tips[0], EA, Lc * piece[1][0] / ell),
                                     cable(tips[0], tips[1], EA, Lc * piece[1][1] / ell),
                                     cable(tips[1], c.to, EA, Lc * piece[1][2] / ell)};
    double worst = 0;
    int64_t n = cs_linkage_nvars(lk);
    double *ga = cs_malloc(sizeof(double) * (size_t)n), *gb = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lk, q, ga, &err), CS_OK);
    assert_int_equal(cs_linkage_set_cables(lk, 3, three, &err), CS_OK);
    double t3[3];
    cs_linkage_cable_tensions(lk, q, t3);
    for (int k = 0; k < 3; ++k) worst = fmax(worst, fabs(t3[k] - T) / T);
    assert_int_equal(cs_linkage_gradient(lk, q, gb, &err), CS_OK);
    bool *fixed = cs_test_clamp_joint(lk);
    double dg = 0, gn = 0;
    for (int64_t i = 0; i < n; ++i)
        if (!fixed[i]) dg = fmax(dg, fabs(ga[i] - gb[i])), gn = fmax(gn, fabs(gb[i]));
    printf("    three straight cables: tensions within %.2e of T, gradients within %.2e N (free forces %.2e N)\n", worst,
           dg, gn);
    CS_CHECK_REL("three straight cables' tensions vs the threaded cable's", worst, 1e-12);
    assert_true(dg <= 1e-12 * T && gn <= 1e-5 * T); /* gn: the solve's own residual */
    /* rest lengths split as at set time (pieces that cannot slide): not in equilibrium at q */
    double L0 = piece[0][0] + piece[0][1] + piece[0][2];
    for (int k = 0; k < 3; ++k) three[k].rest_length = Lc * piece[0][k] / L0;
    assert_int_equal(cs_linkage_set_cables(lk, 3, three, &err), CS_OK);
    assert_int_equal(cs_linkage_gradient(lk, q, gb, &err), CS_OK);
    gn = 0;
    for (int64_t i = 0; i < n; ++i)
        if (!fixed[i]) gn = fmax(gn, fabs(gb[i]));
    printf("    with the rest lengths split at set time: free forces %.3e N\n", gn);
    assert_true(gn > 1e-3 * T);
    cs_free(ga), cs_free(gb), cs_free(fixed), cs_free(q);
    cs_linkage_destroy(&lk);
}

/* Threaded cables in a linkage file (the fuzz seed fuzz/corpus/linkage/cables_threaded.json): the
 * via lists read, and written back with the state: the same points, the current rest lengths. */
static void cables_threaded_file_roundtrip(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *f = cs_linkage_file_load("fuzz/corpus/linkage/cables_threaded.json", &err);
    if (!f) fail_msg("%s", err.message);
    int64_t n, m;
    const cs_linkage_cable_def *c = cs_linkage_file_cables(f, &n);
    assert_int_equal(n, 2);
    assert_true(c[0].nvia == 3 && c[0].via[1].kind == CS_CABLE_JOINT && c[0].via[2].kind == CS_CABLE_VERTEX &&
                c[0].via[2].segment == 3 && c[0].from.kind == CS_CABLE_ANCHOR && c[0].to.kind == CS_CABLE_ANCHOR);
    assert_true(c[1].nvia == 1 && c[1].via[0].joint == 0);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    if (!lk) fail_msg("%s", err.message);
    assert_int_equal(cs_linkage_set_cable_shortening(lk, 0.1, &err), CS_OK);
    char *text = cs_linkage_file_json(f, lk, NULL, &err);
    assert_non_null(text);
    cs_linkage_file *g = cs_linkage_file_parse(text, "written.json", &err);
    if (!g) fail_msg("%s", err.message);
    const cs_linkage_cable_def *w = cs_linkage_file_cables(g, &m);
    double L[2];
    cs_linkage_cable_rest_lengths(lk, L);
    assert_int_equal(m, 2);
    for (int k = 0; k < 2; ++k) {
        printf("    cable %d: %lld via points written, rest length %.17g m (current %.17g m)\n", k,
               (long long)w[k].nvia, w[k].rest_length, L[k]);
        assert_true(w[k].nvia == c[k].nvia && w[k].rest_length == L[k] && w[k].from.kind == c[k].from.kind);
        for (int64_t v = 0; v < c[k].nvia; ++v)
            assert_true(w[k].via[v].kind == c[k].via[v].kind && w[k].via[v].joint == c[k].via[v].joint &&
                        w[k].via[v].segment == c[k].via[v].segment && w[k].via[v].vertex == c[k].via[v].vertex);
    }
    cs_free(text);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&g), cs_linkage_file_destroy(&f);
}

/* The progress callback sees the linkage at the state of the step it reports, also for the steps of
 * a branch switch, which are computed before any of them is reported (the polar net buckles on the
 * way down, both sides followed): the energy at the linkage's state is the record's. */
typedef struct watch_ctx {
    cs_linkage *lk;
    int calls, switched;
    double worst;
} watch_ctx;

static bool watch_step(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)step, (void)nsteps;
    watch_ctx *w = ctx;
    double e = cs_linkage_energy(w->lk, cs_linkage_state(w->lk), NULL);
    w->worst = fmax(w->worst, fabs(e - rec->energy) / fabs(rec->energy));
    if (getenv("XV")) fprintf(stderr, "watch step %d branch %d mismatch %.3e\n", step, rec->branch, fabs(e - rec->energy) / fabs(rec->energy));
    w->calls++, w->switched += rec->branch != 0;
    return true;
}

static void cables_callback_sees_step_state(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    enum { K = 8 };
    cs_deploy_step st[K];
    watch_ctx w = {lk, 0, 0, 0.0};
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.delta_angle = -0.4, def.progress = watch_step, def.progress_ctx = &w;
    cs_error err;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
    printf("    %d callbacks, %d after a branch switch; largest energy mismatch %.2e\n", w.calls, w.switched, w.worst);
    assert_int_equal(w.calls, K);
    assert_true(w.switched == 1 && w.worst == 0.0);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    assert_true(e == st[K - 1].energy); /* back at the last state after the callbacks */
    assert_memory_equal(q, cs_linkage_state(lk), sizeof(double) * (size_t)cs_linkage_nvars(lk));
    cs_free(q);
    cs_linkage_destroy(&lk);
}

int test_cables_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(cables_derivatives),
        cmocka_unit_test(cables_mixed_derivatives),
        cmocka_unit_test(cables_invalid),
        cmocka_unit_test(cables_deploy_matches_torque),
        cmocka_unit_test(cables_slack_changes_nothing),
        cmocka_unit_test(cables_cantilever_tip),
        cmocka_unit_test(cables_threaded_equal_tension),
        cmocka_unit_test(cables_threaded_file_roundtrip),
        cmocka_unit_test(cables_callback_sees_step_state),
    };
    return cmocka_run_group_tests_name("cables", tests, NULL, NULL);
}
