/* Tests of status codes, error reports and the allocator. */
#include "test_util.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "cshell/base.h"
#include "cshell/rod.h"
#include "test_alloc.h"

static void error_set_formats_message(void **state)
{
    (void)state;
    cs_error err;
    cs_error_clear(&err);
    assert_int_equal(err.status, CS_OK);
    cs_status st = cs_error_set(&err, CS_ERR_INVALID, "field '%s' must be > %d", "E", 0);
    assert_int_equal(st, CS_ERR_INVALID);
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_string_equal(err.message, "field 'E' must be > 0");
    assert_int_equal(cs_error_set(NULL, CS_ERR_IO, "ignored"), CS_ERR_IO);
}

/* Reports stay one line whatever they quote: a JSON key with a line break once split the
 * message of the cross-section reader over two lines (found by fuzzing). */
static void error_set_keeps_one_line(void **state)
{
    (void)state;
    cs_error err;
    cs_error_set(&err, CS_ERR_PARSE, "f.json: %s: unknown key", "young0 ]opi\n\tx\x01\x7f");
    assert_string_equal(err.message, "f.json: young0 ]opi  x??: unknown key");
}

static void status_names_are_distinct(void **state)
{
    (void)state;
    const cs_status all[] = {CS_OK, CS_NOT_CONVERGED, CS_STALLED, CS_NOT_POSDEF, CS_ERR_INVALID,
                             CS_ERR_NOMEM, CS_ERR_NUMERIC, CS_ERR_IO, CS_ERR_PARSE, CS_ERR_BACKEND};
    size_t n = sizeof all / sizeof all[0];
    for (size_t i = 0; i < n; ++i)
        for (size_t j = i + 1; j < n; ++j)
            assert_true(strcmp(cs_status_name(all[i]), cs_status_name(all[j])) != 0);
    assert_string_equal(cs_status_name((cs_status)42), "unknown");
}

static void finite_check_detects_nan_and_inf(void **state)
{
    (void)state;
    double v[3] = {1.0, 2.0, 3.0};
    assert_true(cs_all_finite(v, 3));
    v[1] = NAN;
    assert_false(cs_all_finite(v, 3));
    v[1] = INFINITY;
    assert_false(cs_all_finite(v, 3));
    /* the check runs over blocks: every position of a longer vector, both signs, NaN and Inf,
     * while the largest finite values, subnormals and -0 pass */
    enum { N = 700 };
    double w[N];
    for (int i = 0; i < N; ++i) w[i] = i % 3 == 0 ? -DBL_MAX : i % 3 == 1 ? DBL_TRUE_MIN : -0.0;
    assert_true(cs_all_finite(w, N));
    assert_true(cs_all_finite(w, 0));
    const double bad[4] = {NAN, -NAN, INFINITY, -INFINITY};
    for (int i = 0; i < N; i += 37)
        for (int k = 0; k < 4; ++k) {
            double keep = w[i];
            w[i] = bad[k];
            assert_false(cs_all_finite(w, N));
            assert_true(cs_all_finite(w, (size_t)i)); /* the entries before it are finite */
            w[i] = keep;
        }
    w[N - 1] = NAN;
    assert_false(cs_all_finite(w, N));
}

/* The counters follow every block (bytes, blocks, calls), blocks are 16-byte aligned and zeroed
 * by cs_calloc, and an overflowing size fails instead of wrapping. */
static void allocator_counts_blocks(void **state)
{
    (void)state;
    cs_alloc_stats s0 = cs_alloc_stats_get();
    char *a = cs_malloc(100);
    double *b = cs_calloc(10, sizeof(double));
    char *c = cs_strdup("cshell");
    assert_non_null(a), assert_non_null(b), assert_non_null(c);
    assert_int_equal((uintptr_t)a % 16, 0), assert_int_equal((uintptr_t)b % 16, 0);
    for (int i = 0; i < 10; ++i) assert_true(b[i] == 0.0);
    assert_string_equal(c, "cshell");
    cs_alloc_stats s1 = cs_alloc_stats_get();
    assert_int_equal(s1.bytes - s0.bytes, 100 + 10 * sizeof(double) + 7);
    assert_int_equal(s1.blocks - s0.blocks, 3);
    assert_int_equal(s1.calls - s0.calls, 3);
    assert_true(s1.peak_bytes >= s1.bytes);
    memset(a, 'x', 100);
    a = cs_realloc(a, 300);
    assert_non_null(a);
    assert_true(a[99] == 'x');
    assert_int_equal(cs_alloc_stats_get().bytes - s0.bytes, 300 + 10 * sizeof(double) + 7);
    assert_null(cs_calloc(SIZE_MAX / 2, 4));
    assert_null(cs_malloc(SIZE_MAX));
    assert_int_equal(cs_alloc_stats_get().failures - s0.failures, 2);
    cs_free(a), cs_free(b), cs_free(c), cs_free(NULL);
    cs_alloc_stats s2 = cs_alloc_stats_get();
    assert_int_equal(s2.bytes, s0.bytes);
    assert_int_equal(s2.blocks, s0.blocks);
}

/* Failure injection: whichever allocation of cs_rod_create fails, it returns NULL with
 * CS_ERR_NOMEM and leaves nothing allocated. */
static void allocator_failure_injection(void **state)
{
    (void)state;
    double pts[15];
    cs_rod_edge_props props[4];
    for (int i = 0; i < 5; ++i) pts[3 * i] = 0.1 * i, pts[3 * i + 1] = 0.01 * i * i, pts[3 * i + 2] = 0;
    for (int j = 0; j < 4; ++j) props[j] = (cs_rod_edge_props){1e3, {1, 0, 2}, 0.5, 0};
    cs_rod_def def = cs_rod_def_default();
    def.nv = 5, def.rest_points = pts, def.props = props;
    cs_error err;
    test_alloc_install();
    /* the whole call once, counted */
    cs_alloc_stats s0 = cs_alloc_stats_get();
    cs_rod *rod = cs_rod_create(&def, &err);
    assert_non_null(rod);
    long n = test_alloc_calls();
    assert_true(n > 1);
    cs_rod_destroy(&rod);
    printf("    cs_rod_create: %ld allocations\n", n);
    for (long k = 1; k <= n; ++k) {
        test_alloc_fail_at(k);
        cs_error_clear(&err);
        rod = cs_rod_create(&def, &err);
        if (rod) fail_msg("allocation %ld of %ld failed, but cs_rod_create succeeded", k, n);
        assert_true(test_alloc_failed());
        assert_int_equal(err.status, CS_ERR_NOMEM);
        assert_int_equal(cs_alloc_stats_get().bytes, s0.bytes);
        assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
    }
    test_alloc_fail_at(n + 1);
    rod = cs_rod_create(&def, &err);
    assert_non_null(rod);
    assert_false(test_alloc_failed());
    cs_rod_destroy(&rod);
    test_alloc_uninstall();
}

/* Strict numbers: the whole text, finite, in range; pieces of a longer text; long texts. */
static void parse_numbers_are_strict(void **state)
{
    (void)state;
    double v = -1;
    assert_true(cs_parse_double("2.5e-3", 6, &v) && v == 2.5e-3);
    assert_true(cs_parse_double("0.25,9", 4, &v) && v == 0.25); /* a piece: the first 4 characters */
    const char *bad[] = {"", "1x", "x", "inf", "nan", "1e999", "1e-400", "1,2", "0.5 "};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        v = -1;
        if (cs_parse_double(bad[i], strlen(bad[i]), &v) || v != -1) fail_msg("'%s' read as a number", bad[i]);
    }
    char longer[200];
    memset(longer, '0', sizeof longer);
    longer[0] = '1', longer[1] = '.', longer[sizeof longer - 1] = '\0'; /* longer than the stack buffer */
    assert_true(cs_parse_double(longer, strlen(longer), &v) && v == 1);
    int64_t k = 0;
    assert_true(cs_parse_int64("-12", 3, -100, 100, &k) && k == -12);
    assert_true(cs_parse_int64("100", 3, -100, 100, &k) && k == 100);
    assert_false(cs_parse_int64("101", 3, -100, 100, &k));
    assert_false(cs_parse_int64("1.0", 3, -100, 100, &k));
    assert_false(cs_parse_int64("99999999999999999999", 20, INT64_MIN, INT64_MAX, &k));
    assert_int_equal(k, 100);
    double list[3];
    int64_t n = 0;
    assert_true(cs_parse_double_list("1,-2,3e1", list, 3, &n) && n == 3 && list[1] == -2 && list[2] == 30);
    assert_false(cs_parse_double_list("1,2,3,4", list, 3, &n));
    assert_false(cs_parse_double_list("1,,3", list, 3, &n));
    assert_false(cs_parse_double_list("1,2,", list, 3, &n));
}

int test_base_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(error_set_formats_message),
        cmocka_unit_test(parse_numbers_are_strict),
        cmocka_unit_test(error_set_keeps_one_line),
        cmocka_unit_test(status_names_are_distinct),
        cmocka_unit_test(finite_check_detects_nan_and_inf),
        cmocka_unit_test(allocator_counts_blocks),
        cmocka_unit_test(allocator_failure_injection),
    };
    return cmocka_run_group_tests_name("base", tests, NULL, NULL);
}
