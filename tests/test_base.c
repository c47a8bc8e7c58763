/* Tests of status codes and error reports. */
#include "test_util.h"

#include <float.h>
#include <math.h>
#include <string.h>

#include "cshell/base.h"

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

int test_base_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(error_set_formats_message),
        cmocka_unit_test(status_names_are_distinct),
        cmocka_unit_test(finite_check_detects_nan_and_inf),
    };
    return cmocka_run_group_tests_name("base", tests, NULL, NULL);
}
