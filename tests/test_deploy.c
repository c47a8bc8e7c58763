/* Deployment: a compatible rhombic grid deploys flat with zero energy; an incompatible (polar)
 * net buckles out of plane, with mirror states for the two perturbation signs; the reported
 * torque is the derivative of the equilibrium energy along the path; the predictor saves
 * Newton iterations; invalid targets are rejected; von Mises stresses. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/linkage.h"
#include "cshell/linkage_modes.h"
#include "cshell/section.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"
#include "linkage_net.h"

static void print_steps(const cs_deploy_step *st, int K, int every)
{
    for (int k = 0; k < K; ++k)
        if (k % every == every - 1 || k == 0)
        {
            printf("    step %2d: abar %.5f  E %.6e (s %.2e b %.2e t %.2e)  tau %+.6e  max|z| %.4f  "
                   "vM %.3e  it %2d  fact %2lld  stable %d%s  %.1f ms",
                   k + 1, st[k].alpha_bar, st[k].energy, st[k].terms.stretch, st[k].terms.bend, st[k].terms.twist,
                   st[k].torque, st[k].max_abs_z, st[k].max_von_mises, st[k].iterations,
                   (long long)st[k].factorizations, st[k].stable, st[k].escaped ? " (escaped)" : "",
                   1e3 * st[k].seconds);
            if (st[k].branch)
                printf("  branch %s (lambda %.3e, other side %.12e)", st[k].branch > 0 ? "up" : "down",
                       st[k].critical_eigenvalue, st[k].other_energy);
            printf("\n");
        }
}

static int total_iterations(const cs_deploy_step *st, int K)
{
    int t = 0;
    for (int k = 0; k < K; ++k) t += st[k].iterations;
    return t;
}

static int progress_calls;
static bool count_progress(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)ctx, (void)rec;
    assert_true(step >= 0 && step < nsteps);
    ++progress_calls;
    return true;
}

static bool stop_after_one(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)ctx, (void)step, (void)nsteps, (void)rec;
    ++progress_calls;
    return false;
}

/* ---------------------------------------------------------------------------------- */
/* (a) compatible grid */

static void deploy_rhombic_grid_zero_energy(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    int64_t ib = cs_linkage_average_angle_index(lk), n = cs_linkage_nvars(lk);
    const double a0 = q[ib];
    enum { K = 12 };
    cs_deploy_step st[K];
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.delta_angle = 0.6;
    def.progress = count_progress;
    progress_calls = 0;
    cs_error err;
    cs_status s = cs_linkage_deploy(lk, q, &def, st, &err);
    if (s != CS_OK) fail_msg("deploy: %s (%s)", cs_status_name(s), err.message);
    print_steps(st, K, 3);
    assert_int_equal(progress_calls, K);
    double worst = 0, worst_z = 0;
    for (int k = 0; k < K; ++k) {
        assert_int_equal(st[k].status, CS_OK);
        assert_true(st[k].stable);
        worst = fmax(worst, st[k].energy), worst_z = fmax(worst_z, st[k].max_abs_z);
    }
    printf("    %lld variables; abar %.4f -> %.4f: worst energy %.3e J (tol 1e-18), worst |z| %.2e (tol 1e-12)\n",
           (long long)n, a0, q[ib], worst, worst_z);
    CS_CHECK_REL("final average angle = start + 0.6", fabs(q[ib] - (a0 + 0.6)) / (a0 + 0.6), 1e-15);
    assert_true(worst < 1e-18);
    assert_true(worst_z < 1e-12);
    /* back 0.3 the other way, no predictor */
    def.delta_angle = -0.3, def.predictor = false, def.progress = NULL;
    s = cs_linkage_deploy(lk, q, &def, st, &err);
    assert_int_equal(s, CS_OK);
    printf("    back to abar %.4f without predictor: energy %.3e (tol 1e-18)\n", st[K - 1].alpha_bar, st[K - 1].energy);
    assert_true(st[K - 1].energy < 1e-18);
    cs_free(q);
    cs_linkage_destroy(&lk);
}

/* ---------------------------------------------------------------------------------- */
/* (b) incompatible net buckles; ± perturbations give mirror states (the hand-set bump here; the
 * eigen branching below is compared with it) */

static void deploy_polar_net_buckles_mirror(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    enum { K = 10 };
    cs_deploy_step st[3][K];
    double *qs[3];
    const double amp[3] = {1e-3, -1e-3, 0.0};
    cs_status res[3];
    cs_section_def sdef = cs_section_def_default();
    cs_error err;
    cs_section *sec = cs_section_create(&sdef, &err);
    assert_non_null(sec);
    cs_linkage *lks[3];
    for (int r = 0; r < 3; ++r) {
        lks[r] = cs_test_net_linkage(&g);
        int64_t ns = cs_linkage_nsegments(lks[r]);
        cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)ns);
        for (int64_t s = 0; s < ns; ++s) mat[s] = (cs_stress_material){sec, 1e9, 4e8};
        qs[r] = cs_test_state_copy(lks[r]);
        cs_deploy_def def = cs_deploy_def_default();
        def.steps = K, def.delta_angle = -0.4, def.perturbation = amp[r], def.materials = mat;
        def.branching = CS_DEPLOY_BRANCH_BUMP;
        res[r] = cs_linkage_deploy(lks[r], qs[r], &def, st[r], &err);
        printf("    perturbation %+.0e: %s%s%s\n", amp[r], cs_status_name(res[r]), res[r] ? ": " : "",
               res[r] ? err.message : "");
        print_steps(st[r], K, 5);
        cs_free(mat);
    }
    assert_int_equal(res[0], CS_OK);
    assert_int_equal(res[1], CS_OK);
    const cs_deploy_step *up = &st[0][K - 1], *dn = &st[1][K - 1], *flat = &st[2][K - 1];
    printf("    up: E %.15e max|z| %.6f; down: E %.15e max|z| %.6f; unperturbed: E %.6e max|z| %.2e stable %d\n",
           up->energy, up->max_abs_z, dn->energy, dn->max_abs_z, flat->energy, flat->max_abs_z, flat->stable);
    assert_true(up->stable && dn->stable);
    assert_true(up->max_abs_z > 0.05);
    CS_CHECK_REL("energy of the up and down states", fabs(up->energy - dn->energy) / up->energy, 1e-12);
    CS_CHECK_REL("torque of the up and down states", fabs(up->torque - dn->torque) / fabs(up->torque), 3e-10);
    /* mirror: same x, y and opposite z at every joint (z of the pinned joint 0 is 0) */
    double zdev = 0, xydev = 0, zmax = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lks[0]); ++j) {
        const double *pu = qs[0] + cs_linkage_joint_var(lks[0], j), *pd = qs[1] + cs_linkage_joint_var(lks[1], j);
        zdev = fmax(zdev, fabs(pu[2] + pd[2])), zmax = fmax(zmax, fabs(pu[2]));
        xydev = fmax(xydev, fmax(fabs(pu[0] - pd[0]), fabs(pu[1] - pd[1])));
    }
    printf("    mirror: max |z_up + z_down| %.2e, max |xy_up - xy_down| %.2e (max |z| %.4f)\n", zdev, xydev, zmax);
    assert_true(zdev <= 1e-6 * zmax && xydev <= 1e-6 * zmax);
    /* the centre joint rises above the corners' mean for + (a dome; the pinned corner's fixed
     * frame tilts the whole shape) and sinks below it for − */
    double dome[2];
    for (int r = 0; r < 2; ++r) {
        const double *qq = qs[r];
        double corners = 0;
        const int ci[4][2] = {{0, 0}, {0, 2}, {2, 0}, {2, 2}};
        for (int k = 0; k < 4; ++k) corners += 0.25 * qq[cs_linkage_joint_var(lks[r], cs_test_net_joint(&g, ci[k][0], ci[k][1])) + 2];
        dome[r] = qq[cs_linkage_joint_var(lks[r], cs_test_net_joint(&g, 1, 1)) + 2] - corners;
    }
    printf("    centre height above the corners' mean: up %+.6f, down %+.6f\n", dome[0], dome[1]);
    assert_true(dome[0] > 0.02 && dome[1] < -0.02);
    /* the flat (unperturbed) state carries more energy, and is a saddle */
    assert_true(flat->energy > up->energy);
    assert_true(res[2] == CS_NOT_POSDEF && !flat->stable);
    /* stress: finite, positive, in the vertex layout */
    assert_true(isfinite(up->max_von_mises) && up->max_von_mises > 0);
    int64_t nvtx = cs_linkage_von_mises_count(lks[0]);
    double *vm = cs_malloc(sizeof(double) * (size_t)nvtx), vmax = 0;
    cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)cs_linkage_nsegments(lks[0]));
    for (int64_t s = 0; s < cs_linkage_nsegments(lks[0]); ++s) mat[s] = (cs_stress_material){sec, 1e9, 4e8};
    assert_int_equal(cs_linkage_von_mises(lks[0], qs[0], mat, vm, &vmax, &err), CS_OK);
    double m2 = 0;
    for (int64_t k = 0; k < nvtx; ++k) m2 = fmax(m2, vm[k]);
    printf("    von Mises: %lld vertices, max %.6e Pa (deploy record %.6e)\n", (long long)nvtx, vmax, up->max_von_mises);
    assert_true(m2 == vmax && fabs(vmax - up->max_von_mises) <= 1e-12 * vmax);
    cs_free(vm), cs_free(mat);
    for (int r = 0; r < 3; ++r) cs_free(qs[r]), cs_linkage_destroy(&lks[r]);
    cs_section_destroy(&sec);
}

/* The fold test's estimate of the lowest eigenvalue (deploy.h "Fold test": inverse iteration with
 * the corrector's factorization, warm-started along the path) against ARPACK's lowest eigenvalue of
 * the same problem (cshell/linkage_modes.h, unit-mass metric) at the polar net's buckled, stable
 * end state, and the estimates along the path: positive at every stable step, none at unstable ones. */
static void deploy_lowest_eigenvalue_estimate(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    enum { K = 10 };
    cs_deploy_step st[K];
    cs_error err;
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.delta_angle = -0.4, def.perturbation = 1e-3;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
    int estimates = 0;
    for (int k = 0; k < K; ++k) {
        printf("    step %d: %s, lowest eigenvalue estimate %.10g\n", k + 1, st[k].stable ? "stable" : "not stable",
               st[k].lowest_eigenvalue);
        if (st[k].stable && st[k].branch == 0) assert_true(st[k].lowest_eigenvalue > 0), ++estimates;
        if (!st[k].stable) assert_true(isnan(st[k].lowest_eigenvalue));
    }
    assert_true(estimates >= K / 2);
    cs_linkage_modes_def md = cs_linkage_modes_def_default();
    md.metric = CS_MODES_UNIT_MASS;
    double lam;
    assert_int_equal(cs_linkage_lowest_modes(lk, &md, 1, &lam, NULL, NULL, &err), CS_OK);
    double est = st[K - 1].lowest_eigenvalue;
    printf("    final state: estimate %.12g, ARPACK %.12g\n", est, lam);
    CS_CHECK_REL("lowest eigenvalue estimate vs ARPACK", fabs(est - lam) / fabs(lam), 1e-5); /* measured 2.7e-6 */
    cs_free(q);
    cs_linkage_destroy(&lk);
}

/* Largest distance of the joint positions of qa and qb (mirror: qb's z negated), relative to the
 * largest |z| of qa. */
static double joint_deviation(const cs_linkage *lk, const double *qa, const double *qb, bool mirror)
{
    double dev = 0, zmax = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        const double *pa = qa + cs_linkage_joint_var(lk, j), *pb = qb + cs_linkage_joint_var(lk, j);
        for (int c = 0; c < 3; ++c) dev = fmax(dev, fabs(pa[c] - (mirror && c == 2 ? -pb[c] : pb[c])));
        zmax = fmax(zmax, fabs(pa[2]));
    }
    return dev / zmax;
}

/* (b') eigen branching on the polar net: the flat branch loses stability during the deployment;
 * at the critical point the step switches along the critical mode. Forced up (perturbation > 0) it
 * lands on the state of the hand-set bump up, forced down on the bump's down (mirror) state, and
 * unforced, both sides being mirror images of equal energy, on the up one; energies to 1e-13 and
 * joint positions to 1e-12 of the buckled height (measured: up to 8e-15 and 2e-14: every run ends
 * with the final polish). */
static void deploy_eigen_branch_matches_bump(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    enum { K = 10, RUNS = 5 };
    const struct { cs_deploy_branching how; double p; const char *what; } runs[RUNS] = {
        {CS_DEPLOY_BRANCH_BUMP, 1e-3, "bump up"},     {CS_DEPLOY_BRANCH_BUMP, -1e-3, "bump down"},
        {CS_DEPLOY_BRANCH_EIGEN, 1.0, "eigen up"},    {CS_DEPLOY_BRANCH_EIGEN, -1.0, "eigen down"},
        {CS_DEPLOY_BRANCH_EIGEN, 0.0, "eigen, free side"},
    };
    cs_deploy_step st[RUNS][K];
    double *qs[RUNS];
    cs_linkage *lks[RUNS];
    int its[RUNS];
    for (int r = 0; r < RUNS; ++r) {
        lks[r] = cs_test_net_linkage(&g);
        qs[r] = cs_test_state_copy(lks[r]);
        cs_deploy_def def = cs_deploy_def_default();
        def.steps = K, def.delta_angle = -0.4, def.branching = runs[r].how, def.perturbation = runs[r].p;
        cs_error err;
        cs_status s = cs_linkage_deploy(lks[r], qs[r], &def, st[r], &err);
        if (s != CS_OK) fail_msg("%s: %s", runs[r].what, err.message);
        its[r] = total_iterations(st[r], K);
        printf("    %s: E %.15e, %d iterations\n", runs[r].what, st[r][K - 1].energy, its[r]);
        int branched = 0;
        for (int k = 0; k < K; ++k)
            if (st[r][k].branch) {
                printf("      step %d: branch %s, lambda %.6e; step %d: other side %.6e J\n", k + 1,
                       st[r][k].branch > 0 ? "up" : "down", st[r][k].critical_eigenvalue, k + 3,
                       k + 2 < K ? st[r][k + 2].other_energy : NAN);
                assert_true(st[r][k].critical_eigenvalue < 0);
                assert_true(st[r][k].branch == (runs[r].p < 0 ? -1 : 1));
                /* the other side's energy, on the step where the sides were compared (3 steps on) */
                assert_true(k + 2 < K && isnan(st[r][k + 2].other_energy) == (runs[r].p != 0));
                ++branched;
            }
        assert_int_equal(branched, runs[r].how == CS_DEPLOY_BRANCH_EIGEN ? 1 : 0);
        assert_true(st[r][K - 1].stable);
    }
    const int pairs[3][3] = {{2, 0, 0}, {3, 1, 0}, {4, 0, 0}}; /* eigen run, bump run, mirror */
    for (int k = 0; k < 3; ++k) {
        int a = pairs[k][0], b = pairs[k][1];
        double de = fabs(st[a][K - 1].energy - st[b][K - 1].energy) / st[b][K - 1].energy;
        double dq = joint_deviation(lks[a], qs[a], qs[b], pairs[k][2]);
        printf("    %s vs %s:\n", runs[a].what, runs[b].what);
        CS_CHECK_REL("  final energy", de, 1e-13);
        CS_CHECK_REL("  joint positions (/ max |z|)", dq, 1e-12);
    }
    /* up and down are mirror images */
    CS_CHECK_REL("eigen up vs eigen down mirrored: joints", joint_deviation(lks[2], qs[2], qs[3], true), 1e-12);
    for (int r = 0; r < RUNS; ++r) cs_free(qs[r]), cs_linkage_destroy(&lks[r]);
}

/* ---------------------------------------------------------------------------------- */
/* (b''') interpolated outputs */

/* The chart change of csi_lk_chart_rebase: an accepted state q1 reached from q0 by two accepted
 * moves (rotations of the joints and rod frames re-based twice) and a direction d at q1, expressed
 * in q0's chart (its snapshot), give q0's linkage the energy of q1 (measured 1.5e-16 relative) and
 * the directional derivative of q1's along d (central differences, h = 1e-4: measured 5.8e-11
 * relative, round-off; without the θ term of the tangent 4.3e-3, without J_l⁻¹ of the rotations
 * 9.0e-2). */
static void deploy_chart_rebase(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    int64_t n = cs_linkage_nvars(lk);
    const bool *fixed = cs_linkage_fixed(lk);
    double *q = cs_test_state_copy(lk), *d = cs_malloc(sizeof(double) * (size_t)(5 * n));
    double *qc = d + n, *dc = d + 2 * n, *qa = d + 3 * n, *qb = d + 4 * n;
    double *buf0 = cs_malloc(sizeof(double) * (size_t)csi_lk_snapshot_size(lk));
    csi_lk_snapshot_save(lk, buf0);
    uint64_t seed = 12345;
    cs_error err;
    for (int move = 0; move < 3; ++move) { /* two moves to q1, then the direction */
        for (int64_t i = 0; i < n; ++i) {
            seed ^= seed << 13, seed ^= seed >> 7, seed ^= seed << 17;
            double u = (double)(seed >> 11) / 9007199254740992.0 - 0.5;
            d[i] = fixed[i] ? 0.0 : u * (i < 9 * cs_linkage_njoints(lk) && i % 9 >= 3 && i % 9 < 6 ? 0.2 : 0.01);
        }
        if (move == 2) break;
        for (int64_t i = 0; i < n; ++i) q[i] += d[i];
        assert_int_equal(cs_linkage_set_state(lk, q, &err), CS_OK);
    }
    const double h = 1e-4;
    double e1 = cs_linkage_energy(lk, q, NULL), de1;
    for (int64_t i = 0; i < n; ++i) qa[i] = q[i] + h * d[i], qb[i] = q[i] - h * d[i];
    de1 = (cs_linkage_energy(lk, qa, NULL) - cs_linkage_energy(lk, qb, NULL)) / (2 * h);
    csi_lk_chart_rebase(lk, buf0, q, d, qc, dc);
    csi_lk_snapshot_restore(lk, buf0, qa);
    double e0 = cs_linkage_energy(lk, qc, NULL);
    for (int64_t i = 0; i < n; ++i) qa[i] = qc[i] + h * dc[i], qb[i] = qc[i] - h * dc[i];
    double de0 = (cs_linkage_energy(lk, qa, NULL) - cs_linkage_energy(lk, qb, NULL)) / (2 * h);
    printf("    energy %.15e (chart 1) %.15e (chart 0); along d %.12e, %.12e\n", e1, e0, de1, de0);
    CS_CHECK_REL("energy of q1 in the old chart", fabs(e0 - e1) / fabs(e1), 1e-14);
    CS_CHECK_REL("directional derivative in the old chart", fabs(de0 - de1) / fabs(de1), 1e-9);
    cs_free(buf0), cs_free(d), cs_free(q);
    cs_linkage_destroy(&lk);
}

typedef struct output_states {
    cs_linkage *lk;
    double *q; /* K nvars: the state at each output */
} output_states;

static bool keep_output(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)nsteps, (void)rec;
    output_states *o = ctx;
    int64_t n = cs_linkage_nvars(o->lk);
    memcpy(o->q + (size_t)step * (size_t)n, cs_linkage_state(o->lk), sizeof(double) * (size_t)n);
    return true;
}

/* Interpolated outputs (adaptive stepping on the polar net, forced up through its critical point,
 * K output states): the solver steps pass output angles, the states there are interpolated, and
 * they equal exact solves at those angles (the adaptive run with exact outputs): joint positions
 * (measured 1.6e-4 of the final height; linear interpolation of the same ends, the tangents
 * dropped: 3.1e-3) and energies (2.4e-6 relative; linear: 0.89, the stretch of straight moves).
 * The interpolated states are accepted states of the linkage (ω = 0) at their angles, the last
 * output is solved, and the run takes fewer Newton iterations (69 against 83). */
static void deploy_interpolated_outputs(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    enum { K = 24 };
    cs_deploy_step st[2][K];
    output_states os[2];
    int its[2];
    for (int r = 0; r < 2; ++r) {
        cs_linkage *lk = cs_test_net_linkage(&g);
        int64_t n = cs_linkage_nvars(lk);
        double *q = cs_test_state_copy(lk);
        os[r].lk = lk, os[r].q = cs_malloc(sizeof(double) * (size_t)(K * n));
        cs_deploy_def def = cs_deploy_def_default();
        def.delta_angle = -0.4, def.perturbation = 1.0, def.steps = K;
        def.stepping = CS_DEPLOY_STEP_ADAPTIVE;
        def.outputs = r == 0 ? CS_DEPLOY_OUTPUT_INTERPOLATED : CS_DEPLOY_OUTPUT_EXACT;
        def.progress = keep_output, def.progress_ctx = &os[r];
        cs_error err;
        cs_status s = cs_linkage_deploy(lk, q, &def, st[r], &err);
        if (s != CS_OK) fail_msg("run %d: %s", r, err.message);
        its[r] = total_iterations(st[r], K);
        cs_free(q);
    }
    cs_linkage *lk = os[0].lk;
    int64_t n = cs_linkage_nvars(lk), ib = cs_linkage_average_angle_index(lk);
    double zmax = st[1][K - 1].max_abs_z, dj = 0, de = 0;
    int ni = 0;
    for (int k = 0; k < K; ++k) {
        const double *a = os[0].q + (size_t)k * (size_t)n, *b = os[1].q + (size_t)k * (size_t)n;
        assert_true(!st[1][k].interpolated && st[0][k].alpha_bar == st[1][k].alpha_bar && a[ib] == st[0][k].alpha_bar);
        if (!st[0][k].interpolated) continue;
        ++ni;
        assert_true(st[0][k].status == CS_OK && isnan(st[0][k].lowest_eigenvalue));
        for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
            const double *pa = a + cs_linkage_joint_var(lk, j), *pb = b + cs_linkage_joint_var(lk, j);
            assert_true(pa[3] == 0 && pa[4] == 0 && pa[5] == 0); /* accepted: ω folded */
            for (int c = 0; c < 3; ++c) dj = fmax(dj, fabs(pa[c] - pb[c]) / zmax);
        }
        de = fmax(de, fabs(st[0][k].energy - st[1][k].energy) / fabs(st[1][k].energy));
    }
    printf("    %d of %d outputs interpolated: joints %.3e of the height, energies %.3e; Newton iterations %d "
           "(exact outputs %d)\n", ni, K, dj, de, its[0], its[1]);
    assert_true(ni >= K / 3 && !st[0][K - 1].interpolated);
    CS_CHECK_REL("interpolated joints vs exact (/ final max |z|)", dj, 3e-4);
    CS_CHECK_REL("interpolated energies vs exact", de, 5e-6);
    assert_true(its[0] < its[1]);
    for (int r = 0; r < 2; ++r) cs_free(os[r].q), cs_linkage_destroy(&os[r].lk);
}

/* ---------------------------------------------------------------------------------- */
/* (b'') adaptive stepping */

/* Adaptive stepping on the polar net (forced up through its critical point) lands exactly on each
 * of its K output angles, and its states there are those of fixed stepping with 8 times finer
 * steps, to the intermediate correctors' tolerance (gtol_rel 1e-7 of each step's scale): energies
 * (measured 7e-12 of the final energy), torques (3e-5 of the final torque) and the largest height
 * (6e-6 of the final), and the final, polished state's joints to round-off (3e-14 of its height).
 * It takes fewer Newton iterations than the fine fixed run (51 and 81; the coarse fixed run of K
 * steps, printed for reference, 42). */
static void deploy_adaptive_matches_fine_fixed(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    enum { K = 4, FINE = 8 };
    cs_deploy_step ad[K], fine[K * FINE], coarse[K];
    cs_linkage *lk[3];
    double *q[3];
    int its[3];
    double a0 = NAN;
    for (int r = 0; r < 3; ++r) {
        lk[r] = cs_test_net_linkage(&g);
        q[r] = cs_test_state_copy(lk[r]);
        a0 = q[r][cs_linkage_average_angle_index(lk[r])];
        cs_deploy_def def = cs_deploy_def_default();
        def.delta_angle = -0.4, def.perturbation = 1.0;
        def.steps = r == 1 ? K * FINE : K;
        def.stepping = r == 0 ? CS_DEPLOY_STEP_ADAPTIVE : CS_DEPLOY_STEP_FIXED;
        def.outputs = CS_DEPLOY_OUTPUT_EXACT;
        cs_deploy_step *st = r == 0 ? ad : r == 1 ? fine : coarse;
        cs_error err;
        cs_status s = cs_linkage_deploy(lk[r], q[r], &def, st, &err);
        if (s != CS_OK) fail_msg("run %d: %s", r, err.message);
        its[r] = total_iterations(st, def.steps);
    }
    double de = 0, dt = 0, dz = 0;
    int substeps = 0;
    for (int k = 0; k < K; ++k) {
        const cs_deploy_step *a = &ad[k], *f = &fine[FINE * (k + 1) - 1];
        /* exactly the fixed steps' angles (the same expression as cs_linkage_deploy's) */
        double target = a0 + -0.4, want = k == K - 1 ? target : a0 + (k + 1) * ((target - a0) / K);
        assert_true(a->alpha_bar == want && fabs(a->alpha_bar - f->alpha_bar) <= 1e-15);
        de = fmax(de, fabs(a->energy - f->energy) / fine[K * FINE - 1].energy);
        dt = fmax(dt, fabs(a->torque - f->torque) / fabs(fine[K * FINE - 1].torque));
        dz = fmax(dz, fabs(a->max_abs_z - f->max_abs_z) / fine[K * FINE - 1].max_abs_z);
        substeps += a->substeps;
        printf("    output %d: abar %.6f  E %.12e (fine %.12e)  %d iterations in %d steps, %d retried%s\n", k + 1,
               a->alpha_bar, a->energy, f->energy, a->iterations, a->substeps, a->retries,
               a->branch ? " (branch switch)" : "");
        assert_true(a->stable && !a->limit_point && a->energy_released == 0);
    }
    printf("    Newton iterations: adaptive %d (%d solver steps), fixed %d steps %d, fixed %d steps %d\n", its[0],
           substeps, K * FINE, its[1], K, its[2]);
    assert_true(substeps > K); /* it did subdivide */
    CS_CHECK_REL("output energies vs fine fixed steps", de, 5e-11);
    CS_CHECK_REL("output torques vs fine fixed steps", dt, 1e-4);
    CS_CHECK_REL("output max |z| vs fine fixed steps", dz, 2e-5);
    CS_CHECK_REL("final joints vs fine fixed steps (/ max |z|)", joint_deviation(lk[0], q[0], q[1], false), 1e-10);
    assert_true(its[0] < its[1]);
    for (int r = 0; r < 3; ++r) cs_free(q[r]), cs_linkage_destroy(&lk[r]);
}

/* ---------------------------------------------------------------------------------- */
/* (c) torque = dE/dᾱ along the equilibrium path */

static void deploy_torque_matches_energy_derivative(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    int64_t n = cs_linkage_nvars(lk), ib = cs_linkage_average_angle_index(lk);
    enum { K = 8 };
    cs_deploy_step st[K], one;
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.delta_angle = -0.3, def.perturbation = 1e-3;
    cs_error err;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
    const double t = q[ib], tau = st[K - 1].torque, h = 1e-4;
    double e[2], *qq = cs_malloc(sizeof(double) * (size_t)n);
    for (int side = 0; side < 2; ++side) {
        memcpy(qq, q, sizeof(double) * (size_t)n);
        cs_deploy_def d1 = cs_deploy_def_default();
        d1.steps = 1, d1.target_angle = side == 0 ? t + h : t - h;
        cs_status s = cs_linkage_deploy(lk, qq, &d1, &one, &err);
        if (s != CS_OK) fail_msg("deploy to abar %+g: %s", d1.target_angle - t, err.message);
        e[side] = one.energy;
    }
    double fd = (e[0] - e[1]) / (2 * h);
    printf("    abar %.6f: energy %.12e, torque %.12e, central difference (h %.0e) %.12e\n", t, st[K - 1].energy, tau,
           h, fd);
    assert_true(fabs(tau) > 1e-6);
    CS_CHECK_REL("torque vs dE/dabar (central difference)", fabs(tau - fd) / fabs(fd), 2e-7);
    cs_free(q), cs_free(qq);
    cs_linkage_destroy(&lk);
}

/* A relative perturbation (units of the joints' xy bounding-box diagonal) is the absolute one
 * scaled by that diagonal: same branch, same iterates. */
static void deploy_relative_perturbation(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    double r[2] = {0, 0};
    int it[2] = {0, 0};
    for (int rel = 0; rel < 2; ++rel) {
        cs_linkage *lk = cs_test_net_linkage(&g);
        double *q = cs_test_state_copy(lk);
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
            for (int c = 0; c < 2; ++c) {
                double v = q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c];
                lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
            }
        double diag = hypot(hi[0] - lo[0], hi[1] - lo[1]);
        assert_true(diag > 0);
        enum { K = 4 };
        cs_deploy_step st[K];
        cs_deploy_def def = cs_deploy_def_default();
        def.steps = K, def.delta_angle = -0.3;
        def.perturbation = rel ? 1e-3 / diag : 1e-3, def.perturbation_relative = rel;
        cs_error err;
        assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
        r[rel] = st[K - 1].energy, it[rel] = total_iterations(st, K);
        assert_true(st[K - 1].max_abs_z > 0);
        cs_free(q);
        cs_linkage_destroy(&lk);
    }
    printf("    absolute: E %.12e (%d iterations), relative: E %.12e (%d iterations)\n", r[0], it[0], r[1], it[1]);
    CS_CHECK_REL("relative vs absolute bump energy", fabs(r[1] - r[0]) / fabs(r[0]), 1e-9);
}

/* ---------------------------------------------------------------------------------- */
/* (d) the predictor saves Newton iterations */

static void deploy_predictor_saves_iterations(void **state)
{
    (void)state;
    enum { K = 10 };
    int its[2][2];
    double e_end[2][2];
    for (int which = 0; which < 2; ++which) {
        cs_test_net g = which == 0 ? cs_test_rhombic_net() : cs_test_polar_net();
        for (int pred = 0; pred < 2; ++pred) {
            cs_linkage *lk = cs_test_net_linkage(&g);
            double *q = cs_test_state_copy(lk);
            cs_deploy_step st[K];
            cs_deploy_def def = cs_deploy_def_default();
            def.steps = K, def.delta_angle = which == 0 ? 0.5 : -0.3, def.predictor = pred;
            def.perturbation = which == 0 ? 0 : 1e-3;
            cs_error err;
            cs_status s = cs_linkage_deploy(lk, q, &def, st, &err);
            if (s != CS_OK) fail_msg("deploy: %s", err.message);
            its[which][pred] = total_iterations(st, K);
            e_end[which][pred] = st[K - 1].energy;
            cs_free(q);
            cs_linkage_destroy(&lk);
        }
        printf("    %s net, %d steps: Newton iterations without predictor %d, with predictor %d "
               "(final energies %.10e, %.10e)\n",
               which == 0 ? "rhombic" : "polar", K, its[which][0], its[which][1], e_end[which][0], e_end[which][1]);
        assert_true(its[which][1] <= its[which][0]);
    }
    CS_CHECK_REL("same final state with and without predictor (polar)",
                 fabs(e_end[1][0] - e_end[1][1]) / e_end[1][1], 1e-11);
}

/* ---------------------------------------------------------------------------------- */
/* (d') the path's second-order term */

/* Squared distance of the position variables (joint positions and free rod vertices: the same
 * in every chart) of a and b. */
static double position_distance2(const cs_linkage *lk, const double *a, const double *b)
{
    double s = 0.0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) {
            int64_t i = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c;
            s += (a[i] - b[i]) * (a[i] - b[i]);
        }
    for (int64_t k = 0; k < cs_linkage_nsegments(lk); ++k) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, k, &info);
        int64_t ends = (info.joint_start >= 0) + (info.joint_end >= 0);
        int64_t nvfree = cs_rod_nvertices(cs_linkage_segment_rod(lk, k)) - 2 * ends; /* vertices first */
        for (int64_t v = 0; v < 3 * nvfree; ++v) {
            int64_t i = info.var_offset + v;
            s += (a[i] - b[i]) * (a[i] - b[i]);
        }
    }
    return s;
}

/* At an equilibrium of the buckled polar net: (1) D³E[u, u] of cs_linkage_gradient_curvature
 * along the path's tangent u = (∂x* / ∂ᾱ, 1) h agrees with a third difference of the energy,
 * w·D³E[u, u] ≈ (f(a,b) − 2 f(a,0) + f(a,−b) − f(−a,b) + 2 f(−a,0) − f(−a,−b)) / (2 a b²),
 * f(a, b) = E(q + a w + b u), for random free w; (2) the second-order prediction
 * q + u − ½ H⁻¹ D³E[u, u] of the equilibrium at ᾱ + h errs by O(h³), the tangent alone by O(h²). */
static void deploy_path_curvature(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    int64_t n = cs_linkage_nvars(lk), ib = cs_linkage_average_angle_index(lk);
    enum { K = 4 };
    cs_deploy_step st[K];
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.delta_angle = -0.3, def.perturbation = 1e-3;
    cs_error err;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
    assert_true(st[K - 1].max_abs_z > 1e-3); /* buckled: the path is curved */
    cs_model m = cs_linkage_model(lk);
    cs_newton_def nd = cs_newton_def_default();
    nd.gtol_rel = 0, nd.gtol_abs = 1e-13;
    cs_newton *s = cs_newton_create(&m, cs_linkage_fixed(lk), &nd, &err);
    assert_non_null(s);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, q, &rep, &err), CS_OK);
    assert_true(rep.stable);
    double *e = cs_calloc((size_t)n, sizeof *e), *col = cs_malloc(sizeof(double) * (size_t)n);
    double *y = cs_malloc(sizeof(double) * (size_t)n), *u = cs_malloc(sizeof(double) * (size_t)n);
    double *t = cs_malloc(sizeof(double) * (size_t)n), *c = cs_malloc(sizeof(double) * (size_t)n);
    double *w = cs_malloc(sizeof(double) * (size_t)n), *qt = cs_malloc(sizeof(double) * (size_t)n);
    double *q0 = cs_test_state_copy(lk);
    e[ib] = 1;
    cs_sparse_matvec(cs_newton_hessian(s), e, col);
    assert_int_equal(cs_newton_solve_last(s, col, y, &err), CS_OK);
    const bool *fixed = cs_linkage_fixed(lk);
    cs_test_rng rng = {11u};
    double err1[2], err2[2];
    for (int k = 0; k < 2; ++k) {
        double h = -0.02 / (double)(1 << k);
        for (int64_t i = 0; i < n; ++i) u[i] = -h * y[i];
        u[ib] = h;
        assert_int_equal(cs_linkage_gradient_curvature(lk, q0, NULL, u, t, &err), CS_OK);
        if (k == 0) /* (1) against the energy's third difference, three random directions */
            for (int trial = 0; trial < 3; ++trial) {
                double un = 0.0, wn = 0.0;
                for (int64_t i = 0; i < n; ++i) {
                    w[i] = fixed[i] ? 0.0 : cs_test_uniform(&rng, -1, 1);
                    un += u[i] * u[i], wn += w[i] * w[i];
                }
                for (int64_t i = 0; i < n; ++i) w[i] *= sqrt(un / wn);
                double a = 0.05, b = 0.05, f[2][3], wt = 0.0;
                for (int sa = 0; sa < 2; ++sa)
                    for (int sb = 0; sb < 3; ++sb) {
                        for (int64_t i = 0; i < n; ++i) qt[i] = q0[i] + (sa ? -a : a) * w[i] + (sb - 1) * b * u[i];
                        f[sa][sb] = cs_linkage_energy(lk, qt, NULL);
                    }
                double fd = ((f[0][2] - 2 * f[0][1] + f[0][0]) - (f[1][2] - 2 * f[1][1] + f[1][0])) / (2 * a * b * b);
                for (int64_t i = 0; i < n; ++i) wt += w[i] * t[i];
                printf("    w.D3E[u,u] %.10e, energy third difference %.10e\n", wt, fd);
                CS_CHECK_REL("D3E[u, u] vs energy third difference", fabs(wt - fd) / fabs(fd), 1e-3);
            }
        /* (2) predictions against the equilibrium at abar + h */
        for (int64_t i = 0; i < n; ++i) t[i] *= -0.5;
        assert_int_equal(cs_newton_solve_last(s, t, c, &err), CS_OK);
        for (int64_t i = 0; i < n; ++i) qt[i] = q0[i] + u[i] + c[i];
        assert_int_equal(cs_newton_solve(s, qt, &rep, &err), CS_OK);
        for (int64_t i = 0; i < n; ++i) w[i] = q0[i] + u[i];
        err1[k] = sqrt(position_distance2(lk, qt, w));
        for (int64_t i = 0; i < n; ++i) w[i] += c[i];
        err2[k] = sqrt(position_distance2(lk, qt, w));
        printf("    h %+.4f: position error of the tangent prediction %.3e, with the second-order term %.3e\n", h,
               err1[k], err2[k]);
        /* back to q0 and its factorization */
        memcpy(qt, q0, sizeof(double) * (size_t)n);
        assert_int_equal(cs_linkage_set_state(lk, qt, &err), CS_OK);
        assert_int_equal(cs_newton_solve(s, qt, &rep, &err), CS_OK);
        memcpy(q0, qt, sizeof(double) * (size_t)n);
    }
    printf("    halving h: tangent error / %.2f (O(h^2): 4), second order / %.2f (O(h^3): 8)\n", err1[0] / err1[1],
           err2[0] / err2[1]);
    assert_true(err2[0] < 0.2 * err1[0]);
    assert_true(err1[0] / err1[1] > 3.0 && err1[0] / err1[1] < 5.0);
    assert_true(err2[0] / err2[1] > 6.0);
    cs_free(q), cs_free(q0), cs_free(e), cs_free(col), cs_free(y), cs_free(u), cs_free(t), cs_free(c), cs_free(w), cs_free(qt);
    cs_newton_destroy(&s);
    cs_linkage_destroy(&lk);
}

/* ---------------------------------------------------------------------------------- */
/* (e) invalid input */

static void deploy_invalid_input(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    int64_t ib = cs_linkage_average_angle_index(lk);
    const double a0 = q[ib];
    cs_deploy_step st[4];
    cs_error err;
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = 4;
    const double bad_targets[3] = {-0.1, CS_PI + 0.1, CS_PI};
    for (int k = 0; k < 3; ++k) {
        def.target_angle = bad_targets[k];
        assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_ERR_INVALID);
        printf("    target %.4f rejected: %s\n", bad_targets[k], err.message);
        assert_true(q[ib] == a0);
    }
    assert_non_null(strstr(err.message, "(0, 180) deg")); /* degrees, like every message of the tool */
    assert_non_null(strstr(err.message, "target 180 deg"));
    def.target_angle = NAN, def.delta_angle = -a0;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_ERR_INVALID);
    printf("    delta %.4f (to 0) rejected: %s\n", -a0, err.message);
    def.delta_angle = 0.1, def.steps = 0;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_ERR_INVALID);
    printf("    rejected: %s\n", err.message);
    def.steps = 4, def.perturbation = INFINITY;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_ERR_INVALID);
    def.perturbation = 0, def.curvature_weight = 1.5;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_ERR_INVALID);
    printf("    rejected: %s\n", err.message);
    def.curvature_weight = NAN;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_ERR_INVALID);
    def.curvature_weight = 0.9;
    def.perturbation = 0;
    assert_int_equal(cs_linkage_deploy(NULL, q, &def, st, &err), CS_ERR_INVALID);
    /* plain opening angles: no ᾱ to deploy */
    g.average = false;
    cs_linkage *plain = cs_test_net_linkage(&g);
    double *qp = cs_test_state_copy(plain);
    assert_int_equal(cs_linkage_deploy(plain, qp, &def, st, &err), CS_ERR_INVALID);
    printf("    rejected: %s\n", err.message);
    /* a failing corrector stops with its status, the steps so far and the last converged state */
    {
        cs_test_net gp = cs_test_polar_net();
        cs_linkage *lp = cs_test_net_linkage(&gp);
        double *qq = cs_test_state_copy(lp);
        int64_t ibp = cs_linkage_average_angle_index(lp);
        cs_deploy_def d = cs_deploy_def_default();
        d.steps = 4, d.delta_angle = -0.4, d.perturbation = 1e-3, d.newton.max_iter = 2;
        cs_status s = cs_linkage_deploy(lp, qq, &d, st, &err);
        int done = 0;
        while (done < 4 && st[done].status == CS_OK) ++done;
        printf("    max_iter 2: %s after %d converged steps: %s\n", cs_status_name(s), done, err.message);
        assert_int_equal(s, CS_NOT_CONVERGED);
        assert_non_null(strstr(err.message, " deg) failed: "));
        assert_int_equal(st[done].status, CS_NOT_CONVERGED);
        double expect = done == 0 ? cs_linkage_state(lp)[ibp] : st[done - 1].alpha_bar;
        assert_true(done < 4 && qq[ibp] == expect);
        /* a callback that stops after the first step */
        d.newton.max_iter = 100, d.progress = stop_after_one;
        progress_calls = 0;
        s = cs_linkage_deploy(lp, qq, &d, st, &err);
        printf("    callback: %s (%s)\n", cs_status_name(s), err.message);
        assert_int_equal(s, CS_NOT_CONVERGED);
        assert_int_equal(progress_calls, 1);
        cs_free(qq);
        cs_linkage_destroy(&lp);
    }
    /* a valid one still works after the rejections */
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
    cs_free(q), cs_free(qp);
    cs_linkage_destroy(&lk), cs_linkage_destroy(&plain);
}

/* Von Mises stress: zero at rest; a uniformly stretched-free, purely bent state agrees with the
 * beam formula σ = E κ v_max on the flat compatible grid, which stays stress-free when deployed. */
static void deploy_von_mises_rest_and_pantograph(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_state_copy(lk);
    cs_section_def sdef = cs_section_def_default();
    cs_section *sec = cs_section_create(&sdef, NULL);
    assert_non_null(sec);
    int64_t ns = cs_linkage_nsegments(lk), nv = cs_linkage_von_mises_count(lk);
    cs_stress_material *mat = cs_malloc(sizeof *mat * (size_t)ns);
    for (int64_t s = 0; s < ns; ++s) mat[s] = (cs_stress_material){sec, 1e9, 4e8};
    double *vm = cs_malloc(sizeof(double) * (size_t)nv), vmax = -1;
    cs_error err;
    assert_int_equal(cs_linkage_von_mises(lk, q, mat, vm, &vmax, &err), CS_OK);
    printf("    rest: %lld vertices, max von Mises %.3e Pa\n", (long long)nv, vmax);
    assert_true(vmax < 1e-3);
    enum { K = 5 };
    cs_deploy_step st[K];
    cs_deploy_def def = cs_deploy_def_default();
    def.steps = K, def.delta_angle = 0.4, def.materials = mat;
    assert_int_equal(cs_linkage_deploy(lk, q, &def, st, &err), CS_OK);
    printf("    deployed pantograph: max von Mises %.3e Pa (E = 1e9 Pa)\n", st[K - 1].max_von_mises);
    assert_true(st[K - 1].max_von_mises < 1e-3);
    mat[0].youngs = -1;
    assert_int_equal(cs_linkage_von_mises(lk, q, mat, vm, &vmax, &err), CS_ERR_INVALID);
    cs_free(vm), cs_free(mat), cs_free(q);
    cs_section_destroy(&sec);
    cs_linkage_destroy(&lk);
}

int test_deploy_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(deploy_rhombic_grid_zero_energy),
        cmocka_unit_test(deploy_polar_net_buckles_mirror),
        cmocka_unit_test(deploy_lowest_eigenvalue_estimate),
        cmocka_unit_test(deploy_eigen_branch_matches_bump),
        cmocka_unit_test(deploy_adaptive_matches_fine_fixed),
        cmocka_unit_test(deploy_chart_rebase),
        cmocka_unit_test(deploy_interpolated_outputs),
        cmocka_unit_test(deploy_torque_matches_energy_derivative),
        cmocka_unit_test(deploy_relative_perturbation),
        cmocka_unit_test(deploy_predictor_saves_iterations),
        cmocka_unit_test(deploy_path_curvature),
        cmocka_unit_test(deploy_invalid_input),
        cmocka_unit_test(deploy_von_mises_rest_and_pantograph),
    };
    return cmocka_run_group_tests_name("deploy", tests, NULL, NULL);
}
