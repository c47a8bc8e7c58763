/* Stable states (cshell/states.h) and the rigid alignment they are told apart by (cshell/align.h):
 * the aligned rms is zero to round-off after a rotation and translation, a mirror image is not
 * aligned, and two known configurations are their closed-form distance apart (aligned and as
 * they are); the polar net (which
 * buckles out of plane) has its up and down states as two distinct mirror states of one energy,
 * stable, by energy, with their joint positions, and the linkage is left at its start state; a bad
 * def is an error naming its field. */
#include "test_util.h"

#include <math.h>
#include <string.h>

#include "cshell/align.h"
#include "cshell/states.h"
#include "linkage_net.h"

static void states_alignment(void **state)
{
    (void)state;
    enum { N = 20 };
    double a[3 * N], b[3 * N], m[3 * N];
    cs_test_rng rng = {5u};
    for (int i = 0; i < 3 * N; ++i) a[i] = cs_test_uniform(&rng, -1, 1);
    /* b = R a + t, R a rotation of 0.7 rad about the unit axis (1, 2, 2) / 3 (Rodrigues). */
    double k[3] = {1.0 / 3, 2.0 / 3, 2.0 / 3}, th = 0.7, c = cos(th), s = sin(th), t[3] = {0.3, -1.2, 2.0};
    for (int i = 0; i < N; ++i) {
        const double *x = a + 3 * i;
        double kx = k[0] * x[0] + k[1] * x[1] + k[2] * x[2];
        double cr[3] = {k[1] * x[2] - k[2] * x[1], k[2] * x[0] - k[0] * x[2], k[0] * x[1] - k[1] * x[0]};
        for (int d = 0; d < 3; ++d) b[3 * i + d] = x[d] * c + cr[d] * s + k[d] * kx * (1 - c) + t[d];
        m[3 * i] = -x[0], m[3 * i + 1] = x[1], m[3 * i + 2] = x[2];
    }
    double rigid = cs_aligned_rms(a, b, N), mirror = cs_aligned_rms(a, m, N);
    printf("    rotated and translated: rms %.3e; mirrored: rms %.3e\n", rigid, mirror);
    assert_true(rigid < 1e-14);
    assert_true(mirror > 0.1);
    /* the motion itself: b = R a + t with R of Rodrigues' formula K = [k]x, R = I + s K + (1 - c) K² */
    double R[9], tt[3], Kx[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0}, eR = 0, et = 0;
    double rms = cs_align_rigid(b, a, N, R, tt);
    for (int r = 0; r < 3; ++r) {
        for (int q = 0; q < 3; ++q) {
            double K2 = 0;
            for (int u = 0; u < 3; ++u) K2 += Kx[3 * r + u] * Kx[3 * u + q];
            eR = fmax(eR, fabs(R[3 * r + q] - ((r == q) + s * Kx[3 * r + q] + (1 - c) * K2)));
        }
        et = fmax(et, fabs(tt[r] - t[r]));
    }
    printf("    rigid motion recovered: rotation off by %.3e, translation by %.3e, rms %.3e\n", eR, et, rms);
    assert_true(eR < 1e-13 && et < 1e-13 && fabs(rms - rigid) < 1e-14);
    double Rm[9], tm[3], det;
    assert_true(fabs(cs_align_rigid(a, m, N, Rm, tm) - mirror) < 1e-12);
    det = Rm[0] * (Rm[4] * Rm[8] - Rm[5] * Rm[7]) - Rm[1] * (Rm[3] * Rm[8] - Rm[5] * Rm[6]) +
          Rm[2] * (Rm[3] * Rm[7] - Rm[4] * Rm[6]);
    assert_true(fabs(det - 1) < 1e-13); /* a proper rotation, even for the mirror image */
    /* (±1, 0, 0) against (±2, 0, 0): no rigid motion shortens the pair, each point is 1 off. */
    double p[6] = {-1, 0, 0, 1, 0, 0}, q[6] = {-2, 0, 0, 2, 0, 0};
    CS_CHECK_REL("pair of different lengths: rms 1", fabs(cs_aligned_rms(p, q, 2) - 1), 1e-15);
    assert_true(cs_aligned_rms(a, b, 0) == 0);
    /* as they are: the pair shifted by 0.3 along z is 0.3 off, over the diagonal 2 of (±1, 0, 0) */
    double r[6] = {-1, 0, 0.3, 1, 0, 0.3};
    CS_CHECK_REL("shifted pair: relative rms 0.15", fabs(cs_relative_rms(p, r, 2) - 0.15) / 0.15, 1e-15);
    assert_true(cs_aligned_rms(p, r, 2) < 1e-15); /* a translation aligns it */
}

static void states_polar_net(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    int64_t n = cs_linkage_nvars(lk);
    double *q0 = cs_test_state_copy(lk);
    double start = q0[cs_linkage_average_angle_index(lk)];
    cs_states_def d = cs_states_def_default();
    d.angle = start - 0.3, d.steps = 4, d.modes = 1;
    cs_states_result res;
    cs_error err;
    assert_int_equal(cs_linkage_states(lk, &d, &res, &err), CS_OK);
    printf("    %d states:", res.nstates);
    for (int i = 0; i < res.nstates; ++i)
        printf(" [%s: %.10g J, lowest %.4g, found %d]", res.states[i].signature, res.states[i].energy,
               res.states[i].lowest_eigenvalue, res.states[i].found);
    printf("\n");
    assert_true(res.nstates >= 2);
    const cs_stable_state *up = NULL, *down = NULL;
    for (int i = 0; i < res.nstates; ++i) {
        const cs_stable_state *s = &res.states[i];
        assert_true(s->lowest_eigenvalue > 0);
        if (i > 0) assert_true(s->energy >= res.states[i - 1].energy);
        if (s->index == 1) up = s;
        if (s->index == 2) down = s;
        for (int64_t j = 0; j < res.njoints; ++j)
            for (int c = 0; c < 3; ++c) assert_true(s->joints[3 * j + c] == s->q[cs_linkage_joint_var(lk, j) + c]);
        assert_true(s->q[cs_linkage_average_angle_index(lk)] == d.angle);
    }
    assert_non_null(up);
    assert_non_null(down);
    assert_string_equal(up->origin, "deployed, up at every critical point");
    CS_CHECK_REL("energy of the up and down states", fabs(up->energy - down->energy) / up->energy, 1e-12);
    double zsum = 0;
    for (int64_t j = 0; j < res.njoints; ++j) zsum += fabs(up->joints[3 * j + 2] + down->joints[3 * j + 2]);
    assert_true(zsum < 1e-6 * res.diagonal); /* mirror images in z */
    for (int i = 0; i < CS_STATES_NRUNS; ++i) assert_int_equal(res.nrecords[i], d.steps + 1);
    assert_true(res.runs[0][0].alpha_bar == start);
    assert_memory_equal(cs_linkage_state(lk), q0, sizeof(double) * (size_t)n); /* left at the start */
    cs_states_result_free(&res);
    assert_int_equal(res.nstates, 0);
    d.modes = CS_STATES_MAX_MODES + 1;
    assert_int_equal(cs_linkage_states(lk, &d, &res, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "modes"));
    d = cs_states_def_default();
    assert_int_equal(cs_linkage_states(lk, &d, &res, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "angle"));
    cs_free(q0);
    cs_linkage_destroy(&lk);
}

/* The search's progress lines, kept for the checks. */
typedef struct log_lines {
    char text[64][160];
    int n;
} log_lines;

static void keep_line(void *ctx, const char *line)
{
    log_lines *l = ctx;
    if (l->n < 64) snprintf(l->text[l->n++], sizeof l->text[0], "%s", line);
}

/* Lines containing `what`. */
static int count_lines(const log_lines *l, const char *what)
{
    int c = 0;
    for (int i = 0; i < l->n; ++i) c += strstr(l->text[i], what) != NULL;
    return c;
}

/* Pushes along the path on the polar net: with 6 output steps and two path angles, the deployments'
 * states a third and two thirds of the way (records 2 and 4) are considered (the up and down ones
 * distinct, the lower side's the up one again) and pushed, each push's end state considered at that
 * angle; the states at the target are those of the search without path pushes and more, each at
 * the target angle and stable; the pushes cost work; bad budgets are errors naming their field.
 * (This net has no other stable state to continue: tests/cli/states.sh checks the continuations
 * and their budget on lattice_rbf.) */
static void states_path_pushes(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double start = cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)];
    cs_states_def d = cs_states_def_default();
    assert_int_equal(d.path_angles, 1);
    assert_int_equal(d.continuations, 8);
    d.angle = start - 0.3, d.steps = 6, d.modes = 1, d.path_angles = 0;
    cs_states_result base, res;
    cs_error err;
    assert_int_equal(cs_linkage_states(lk, &d, &base, &err), CS_OK);
    log_lines *lines = cs_calloc(1, sizeof *lines);
    assert_non_null(lines);
    d.path_angles = 2, d.log = keep_line, d.log_ctx = lines;
    assert_int_equal(cs_linkage_states(lk, &d, &res, &err), CS_OK);
    for (int i = 0; i < lines->n; ++i) printf("    %s\n", lines->text[i]);
    /* a third of the way the net is still flat (up and down are one state), two thirds of the way
     * it has buckled (two mirror states); each is pushed along its softest mode, both signs */
    for (int j = 0; j < 2; ++j) {
        double deg = base.runs[0][2 + 2 * j].alpha_bar * 180 / CS_PI;
        assert_true(fabs(deg - (start - 0.1 * (j + 1)) * 180 / CS_PI) < 1e-9);
        char line[96];
        snprintf(line, sizeof line, "the up deployment at %.6g deg: new path state 1,", deg);
        assert_int_equal(count_lines(lines, line), 1);
        snprintf(line, sizeof line, "the down deployment at %.6g deg: %s", deg, j == 0 ? "path state 1 again" : "new path state 2,");
        assert_int_equal(count_lines(lines, line), 1);
        snprintf(line, sizeof line, "the lower-side deployment at %.6g deg: path state 1 again", deg);
        assert_int_equal(count_lines(lines, line), 1);
        snprintf(line, sizeof line, "at %.6g deg pushed along mode 1 ", deg);
        assert_int_equal(count_lines(lines, line), j == 0 ? 2 : 4);
    }
    assert_int_equal(count_lines(lines, "pushed along mode 1 "), 4 + 6); /* at the target: two states */
    assert_true(res.work.iterations > base.work.iterations);
    assert_true(res.nstates >= base.nstates);
    for (int i = 0; i < base.nstates; ++i) {
        bool seen = false;
        for (int k = 0; k < res.nstates; ++k) seen = seen || cs_aligned_rms(base.states[i].joints, res.states[k].joints,
                                                                             res.njoints) <= 1e-6 * res.diagonal;
        assert_true(seen);
    }
    for (int k = 0; k < res.nstates; ++k) {
        assert_true(res.states[k].lowest_eigenvalue > 0);
        assert_true(res.states[k].q[cs_linkage_average_angle_index(lk)] == d.angle);
    }
    cs_states_result_free(&res);
    d.continuations = -1;
    assert_int_equal(cs_linkage_states(lk, &d, &res, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "continuations"));
    d.continuations = 8, d.path_angles = CS_STATES_MAX_PATH + 1;
    assert_int_equal(cs_linkage_states(lk, &d, &res, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "path_angles"));
    cs_states_result_free(&base);
    cs_free(lines);
    cs_linkage_destroy(&lk);
}

int test_states_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(states_alignment),
        cmocka_unit_test(states_polar_net),
        cmocka_unit_test(states_path_pushes),
    };
    return cmocka_run_group_tests_name("states", tests, NULL, NULL);
}
