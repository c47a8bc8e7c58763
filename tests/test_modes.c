/* Modes of a linkage: the lumped mass in the reduced variables against finite differences of the
 * joint maps and the rods' total mass; a compatible rhombic grid of straight rods has exactly its
 * mechanisms as zero modes (6 rigid motions + 1 deployment, fewer with a pinned joint and ᾱ held);
 * the lowest eigenvalue agrees with the Newton solver's stability verdict on a flat saddle and on
 * the buckled state; invalid input. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/linkage_modes.h"
#include "linkage_net.h"

/* Rod masses of every segment at q (joint maps at q), summed as Σ_r m_r (∂x_r/∂q_i)² by central
 * differences of the rod states: the diagonal of Jᵀ M J. */
static void mass_by_differences(cs_linkage *lk, const double *q, double h, double *m)
{
    int64_t n = cs_linkage_nvars(lk), ns = cs_linkage_nsegments(lk), nx = 0;
    for (int64_t s = 0; s < ns; ++s) nx = fmax(nx, cs_rod_nvars(cs_linkage_segment_rod(lk, s)));
    double *qq = cs_malloc(sizeof(double) * (size_t)n), *xp = cs_malloc(sizeof(double) * (size_t)nx);
    double *xm = cs_malloc(sizeof(double) * (size_t)nx), *mr = cs_malloc(sizeof(double) * (size_t)nx);
    for (int64_t i = 0; i < n; ++i) {
        m[i] = 0;
        for (int64_t s = 0; s < ns; ++s) {
            const cs_rod *rod = cs_linkage_segment_rod(lk, s);
            cs_rod_lumped_mass(rod, false, mr);
            memcpy(qq, q, sizeof(double) * (size_t)n);
            qq[i] += h;
            assert_true(cs_linkage_rod_state(lk, qq, s, xp));
            qq[i] -= 2 * h;
            assert_true(cs_linkage_rod_state(lk, qq, s, xm));
            for (int64_t r = 0; r < cs_rod_nvars(rod); ++r) {
                double d = (xp[r] - xm[r]) / (2 * h);
                m[i] += mr[r] * d * d;
            }
        }
    }
    cs_free(qq), cs_free(xp), cs_free(xm), cs_free(mr);
}

/* The lumped mass diag(Jᵀ M_rod J) of a bent, twisted polar net in average-angle mode (a generic
 * state: random free displacements accepted) against central differences of the joint maps, every
 * variable; and a rigid translation carries exactly the rods' total mass. */
static void modes_lumped_mass(void **state)
{
    (void)state;
    cs_test_net g = cs_test_polar_net();
    g.pin = -1;
    cs_linkage *lk = cs_test_net_linkage(&g);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_test_state_copy(lk), *m = cs_malloc(sizeof(double) * (size_t)n);
    double *fd = cs_malloc(sizeof(double) * (size_t)n);
    const bool *fixed = cs_linkage_fixed(lk);
    cs_test_rng rng = {77u};
    for (int64_t i = 0; i < n; ++i)
        if (!fixed[i]) q[i] += cs_test_uniform(&rng, -0.02, 0.02);
    cs_error err;
    assert_int_equal(cs_linkage_set_state(lk, q, &err), CS_OK);
    assert_int_equal(cs_linkage_lumped_mass(lk, false, m, &err), CS_OK);
    mass_by_differences(lk, q, 1e-6, fd);
    double worst = 0, big = 0;
    for (int64_t i = 0; i < n; ++i) big = fmax(big, fabs(fd[i]));
    for (int64_t i = 0; i < n; ++i) worst = fmax(worst, fabs(m[i] - fd[i]) / big);
    printf("    %lld variables: lumped mass vs central differences of the joint maps (h 1e-6)\n", (long long)n);
    CS_CHECK_REL("diag(J^T M J) vs differences (/ max entry)", worst, 2e-9);
    /* total mass: Σ ρA l̄ of the segment rods (the joint edges shared by two segments count once) */
    double total = 0, trans = 0;
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        const double *lb = cs_rod_rest_lengths(rod), *sc = cs_rod_section_scales(rod);
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) total += cs_rod_edge(rod, e)->rhoA * sc[e] * sc[e] * lb[e];
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        int64_t ends = (info.joint_start >= 0) + (info.joint_end >= 0), nvfree = cs_rod_nvertices(rod) - 2 * ends;
        for (int64_t k = 0; k < nvfree; ++k) trans += m[info.var_offset + 3 * k];
    }
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) trans += m[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P];
    printf("    translation mass %.15g kg, rods' total %.15g kg\n", trans, total);
    CS_CHECK_REL("mass of a rigid translation = total rod mass", fabs(trans - total) / total, 1e-13);
    cs_free(q), cs_free(m), cs_free(fd);
    cs_linkage_destroy(&lk);
}

/* Number of eigenvalues among vals[0..nev) whose magnitude is below tol. */
static int count_below(const double *vals, int nev, double tol)
{
    int c = 0;
    for (int k = 0; k < nev; ++k) c += fabs(vals[k]) <= tol;
    return c;
}

/* A flat 3 x 3 rhombic grid of straight rods at rest (zero energy): its zero modes are exactly its
 * mechanisms. Free in space with free opening angles: 6 rigid motions + 1 deployment (the
 * pantograph opening, every opening angle alike); a pinned joint (p and ω held) removes the 6 rigid
 * motions; average-angle mode with ᾱ held removes the deployment. The next eigenvalue is far above
 * (elastic modes), in the identity and the unit-mass metric. */
static void modes_rhombic_grid_zero_modes(void **state)
{
    (void)state;
    enum { NEV = 10 };
    const struct { bool average; int64_t pin; int zeros; const char *what; } cases[4] = {
        {false, -1, 7, "free, plain angles: 6 rigid + 1 deployment"},
        {false, 0, 1, "pinned joint, plain angles: the deployment"},
        {true, -1, 6, "free, abar held: 6 rigid"},
        {true, 0, 0, "pinned joint, abar held: none"},
    };
    for (int metric = 0; metric < 2; ++metric)
        for (int c = 0; c < 4; ++c) {
            cs_test_net g = cs_test_rhombic_net();
            g.average = cases[c].average, g.pin = cases[c].pin;
            cs_linkage *lk = cs_test_net_linkage(&g);
            cs_linkage_modes_def d = cs_linkage_modes_def_default();
            d.metric = metric == 0 ? CS_MODES_IDENTITY : CS_MODES_UNIT_MASS;
            int64_t n = cs_linkage_nvars(lk);
            double vals[NEV], *modes = cs_malloc(sizeof(double) * (size_t)n * NEV);
            cs_eigen_report rep;
            cs_error err;
            cs_status st = cs_linkage_lowest_modes(lk, &d, NEV, vals, modes, &rep, &err);
            if (st != CS_OK) fail_msg("%s", err.message);
            int z = cases[c].zeros;
            double zmax = 0;
            for (int k = 0; k < z; ++k) zmax = fmax(zmax, fabs(vals[k]));
            printf("    %s metric, %s: lambda %.3e .. %.3e | %.6e %.6e (%d factorizations, %lld solves)\n",
                   metric == 0 ? "identity" : "unit mass", cases[c].what, z > 0 ? vals[0] : NAN,
                   z > 0 ? vals[z - 1] : NAN, vals[z], vals[z + 1], rep.factorizations, (long long)rep.solves);
            /* zero: below 1e-10 of the first elastic eigenvalue (measured: round-off, up to 2e-12 of it) */
            assert_int_equal(count_below(vals, NEV, 1e-10 * vals[z]), z);
            assert_true(vals[z] > 0);
            if (!cases[c].average && cases[c].pin == 0) {
                /* the deployment mode opens every joint alike */
                double a0 = modes[cs_linkage_joint_var(lk, 0) + CS_LINKAGE_ALPHA], spread = 0;
                for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
                    spread = fmax(spread, fabs(modes[cs_linkage_joint_var(lk, j) + CS_LINKAGE_ALPHA] - a0));
                printf("      deployment mode: d alpha %.6e at every joint (spread %.2e)\n", a0, spread);
                assert_true(fabs(a0) > 0 && spread <= 1e-8 * fabs(a0));
            }
            cs_free(modes);
            cs_linkage_destroy(&lk);
        }
}

/* The flat polar net deployed without symmetry breaking sits on a saddle: the Newton verdict
 * (unstable) and a negative lowest eigenvalue with an out-of-plane mode agree; the buckled state
 * (bump up) is stable and its lowest eigenvalue positive. */
static void modes_agree_with_stability(void **state)
{
    (void)state;
    for (int bump = 0; bump < 2; ++bump) {
        cs_test_net g = cs_test_polar_net();
        cs_linkage *lk = cs_test_net_linkage(&g);
        double *q = cs_test_state_copy(lk);
        enum { K = 4 };
        cs_deploy_step st[K];
        cs_deploy_def def = cs_deploy_def_default();
        def.steps = K, def.delta_angle = -0.3, def.branching = CS_DEPLOY_BRANCH_BUMP;
        def.perturbation = bump ? 1e-3 : 0.0;
        cs_error err;
        cs_status s = cs_linkage_deploy(lk, q, &def, st, &err);
        assert_true(s == (bump ? CS_OK : CS_NOT_POSDEF));
        int64_t n = cs_linkage_nvars(lk);
        double vals[2], *modes = cs_malloc(sizeof(double) * (size_t)n * 2);
        assert_int_equal(cs_linkage_lowest_modes(lk, NULL, 2, vals, modes, NULL, &err), CS_OK);
        double zpart = 0, xypart = 0;
        for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
            const double *v = modes + cs_linkage_joint_var(lk, j);
            zpart += v[2] * v[2], xypart += v[0] * v[0] + v[1] * v[1];
        }
        printf("    %s: stable %d, lowest eigenvalues %.6e, %.6e; joint displacement of mode 1: |z|^2 %.3e, "
               "|xy|^2 %.3e\n", bump ? "buckled (bump)" : "flat", st[K - 1].stable, vals[0], vals[1], zpart, xypart);
        assert_true(st[K - 1].stable == (vals[0] > 0));
        if (!bump) assert_true(xypart <= 1e-20 * zpart); /* the flat saddle's critical mode is out of plane */
        cs_free(q), cs_free(modes);
        cs_linkage_destroy(&lk);
    }
}

static void modes_invalid_input(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    g.props.rhoA = 0; /* no density */
    cs_linkage *lk = cs_test_net_linkage(&g);
    cs_linkage_modes_def d = cs_linkage_modes_def_default();
    double vals[3];
    cs_error err;
    d.metric = CS_MODES_MASS;
    assert_int_equal(cs_linkage_lowest_modes(lk, &d, 2, vals, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "no mass"));
    d.metric = CS_MODES_UNIT_MASS; /* the geometric metric needs no density */
    assert_int_equal(cs_linkage_lowest_modes(lk, &d, 2, vals, NULL, NULL, &err), CS_OK);
    assert_int_equal(cs_linkage_lowest_modes(lk, &d, 0, vals, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    d.metric = (cs_modes_metric)7;
    assert_int_equal(cs_linkage_lowest_modes(lk, &d, 2, vals, NULL, NULL, &err), CS_ERR_INVALID);
    assert_int_equal(cs_linkage_lowest_modes(NULL, NULL, 2, vals, NULL, NULL, &err), CS_ERR_INVALID);
    cs_linkage_modes *m = cs_linkage_modes_create(lk, NULL, &err);
    assert_non_null(m);
    cs_sparse *wrong = cs_sparse_create(3, 0, NULL, NULL, NULL);
    assert_int_equal(cs_linkage_modes_lowest(m, lk, wrong, 2, vals, NULL, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    cs_sparse_destroy(&wrong);
    cs_linkage_modes_destroy(&m);
    assert_null(m);
    cs_linkage_destroy(&lk);
}

int test_modes_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(modes_lumped_mass),
        cmocka_unit_test(modes_rhombic_grid_zero_modes),
        cmocka_unit_test(modes_agree_with_stability),
        cmocka_unit_test(modes_invalid_input),
    };
    return cmocka_run_group_tests_name("modes", tests, NULL, NULL);
}
