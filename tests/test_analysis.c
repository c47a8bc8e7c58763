/* Structural analysis of a deployed linkage (cshell/analysis.h) on the shipped example of
 * examples/analysis/: the support reactions balance the applied load, the displacements are
 * measured from the deployed state (kept in the result and its snapshot), the linkage is left at
 * the loaded equilibrium; without supports the pinned joint is clamped; setup errors leave the
 * result unsolved. */
#include "test_util.h"

#include <math.h>
#include <string.h>

#include "cshell/analysis.h"
#include "cshell/linkage_format.h"
#include "cshell/loads_format.h"

#define EXA "examples/analysis/"

static void analysis_balance(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *f = cs_linkage_file_load(EXA "lattice_rbf_deployed.json", &err);
    cs_loads_file *lf = cs_loads_file_load(EXA "loads_self_weight_point.json", &err);
    assert_non_null(f), assert_non_null(lf);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    assert_non_null(lk);
    int64_t n = cs_linkage_nvars(lk);
    double *q0 = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q0, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_analysis_def d = cs_analysis_def_default();
    d.loads = cs_loads_file_loads(lf);
    d.supports = cs_loads_file_supports(lf, &d.nsupports);
    d.materials = cs_linkage_file_stress(f);
    d.yield_stress = cs_linkage_file_yield_stress(f);
    cs_analysis_result r;
    assert_int_equal(cs_linkage_analyze(lk, &d, &r, &err), CS_OK);
    assert_true(r.solved && r.newton.stable && !r.default_supports);
    assert_int_equal(r.nsupports, 4);
    double L = r.load_total[2], R = r.reaction_sum[2];
    printf("    applied load %.10g N, reactions %.10g N; max displacement %.6g mm, utilization %.4g\n", L, R,
           r.max_displacement * 1e3, r.max_utilization);
    CS_CHECK_REL("reactions against the applied load", fabs(R + L) / fabs(L), 1e-8);
    assert_true(fabs(L + 6.6982935) < 1e-6);
    assert_memory_equal(r.q0, q0, sizeof(double) * (size_t)n);
    double jmax = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) jmax = fmax(jmax, r.joint_displacement[j]);
    assert_true(jmax == r.max_joint_displacement && jmax > 1e-4);
    assert_true(r.max_displacement >= r.max_joint_displacement);
    cs_linkage_snapshot_restore(r.deployed, lk);
    assert_memory_equal(cs_linkage_state(lk), q0, sizeof(double) * (size_t)n);
    cs_analysis_result_free(&r);
    assert_null(r.fixed);

    /* no supports: the linkage's pinned joint, clamped (the sliding planes come from the supports:
     * the one of the file's loads is left out with them) */
    d.nsupports = 0, d.supports = NULL;
    assert_int_equal(cs_linkage_set_loads(lk, NULL, &err), CS_OK);
    assert_int_equal(cs_linkage_analyze(lk, &d, &r, &err), CS_OK);
    assert_true(r.default_supports && r.nsupports == 1 && r.supports[0].kind == CS_SUPPORT_FIXED);
    CS_CHECK_REL("clamped: reactions against the applied load", fabs(r.reaction_sum[2] + L) / fabs(L), 1e-12);
    cs_analysis_result_free(&r);

    /* a support out of range: a setup error */
    cs_linkage_support bad = {999, CS_SUPPORT_PINNED, {0, 0, 0}};
    d.nsupports = 1, d.supports = &bad;
    assert_int_equal(cs_linkage_analyze(lk, &d, &r, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_false(r.solved);
    cs_analysis_result_free(&r);
    d.loads = NULL;
    assert_int_equal(cs_linkage_analyze(lk, &d, &r, &err), CS_ERR_INVALID);
    cs_free(q0);
    cs_linkage_destroy(&lk);
    cs_loads_file_destroy(&lf);
    cs_linkage_file_destroy(&f);
}

int test_analysis_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(analysis_balance),
    };
    return cmocka_run_group_tests_name("analysis", tests, NULL, NULL);
}
