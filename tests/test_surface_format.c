/* Tests of the surface files (cshell.surface/1): written patches read back bitwise (polynomial and
 * rational), files written atomically, every error with its message, allocation failures. */
#include <string.h>

#include "cshell/io.h"
#include "cshell/surface_format.h"
#include "cshell/surface_shape.h"
#include "test_alloc.h"
#include "test_tmpdir.h"
#include "test_util.h"

static void assert_same_surface(const cs_surface *a, const cs_surface *b)
{
    for (int d = 0; d < 2; ++d) {
        assert_int_equal(cs_surface_degree(a, d), cs_surface_degree(b, d));
        assert_int_equal(cs_surface_ncontrol(a, d), cs_surface_ncontrol(b, d));
        size_t m = (size_t)(cs_surface_ncontrol(a, d) + cs_surface_degree(a, d) + 1);
        assert_memory_equal(cs_surface_knots(a, d), cs_surface_knots(b, d), m * sizeof(double));
    }
    size_t np = (size_t)(cs_surface_ncontrol(a, 0) * cs_surface_ncontrol(a, 1));
    assert_memory_equal(cs_surface_points(a), cs_surface_points(b), 3 * np * sizeof(double));
    assert_true((cs_surface_weights(a) == NULL) == (cs_surface_weights(b) == NULL));
    if (cs_surface_weights(a)) assert_memory_equal(cs_surface_weights(a), cs_surface_weights(b), np * sizeof(double));
}

/* Every shape written and read back to the same doubles; through a file too. */
static void surface_file_round_trip(void **state)
{
    (void)state;
    cs_error err;
    for (int k = 0; k < 4; ++k) {
        cs_surface_shape_def d = cs_surface_shape_def_default((cs_surface_kind)k);
        d.height = 0.21, d.control_points = 6, d.samples = 20;
        cs_surface *s = cs_surface_shape(&d, NULL, &err);
        assert_non_null(s);
        char *text = cs_surface_format_text(s, k == 1 ? "a \"saddle\"\n" : NULL, k == 2 ? "vault" : NULL, &err);
        assert_non_null(text);
        cs_surface *b = cs_surface_parse(text, "s.json", &err);
        if (!b) fail_msg("%s: %s\n%s", cs_surface_kind_name((cs_surface_kind)k), err.message, text);
        assert_same_surface(s, b);
        if (k == 2) {
            assert_non_null(strstr(text, "\"weights\": [\n    [1, 0."));
            assert_non_null(strstr(text, "\"description\": \"vault\""));
        }
        cs_free(text);
        cs_surface_destroy(&b);
        char path[512];
        test_tmpdir_path("s.json", path, sizeof path);
        assert_int_equal(cs_surface_write(s, "dome", NULL, path, &err), CS_OK);
        b = cs_surface_load(path, &err);
        assert_non_null(b);
        assert_same_surface(s, b);
        cs_surface_destroy(&b);
        cs_surface_destroy(&s);
    }
    assert_int_equal(test_tmpdir_count(".tmp-"), 0);
    assert_null(cs_surface_load("/nonexistent/s.json", &err));
    assert_int_equal(err.status, CS_ERR_IO);
}

static const char *const good_head = "{\"format\": \"cshell.surface/1\", \"degree_u\": 1, \"degree_v\": 1";
static const char *const good_net =
    ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1,1]]]";

static void expect_error(const char *text, cs_status status, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_surface *s = cs_surface_parse(text, "s.json", &err);
    if (s) fail_msg("accepted: %s", text);
    printf("    refused: %s\n", err.message);
    assert_int_equal(err.status, status);
    assert_string_equal(err.message, message);
}

/* Each problem is one line naming the file and the field. */
static void surface_file_errors(void **state)
{
    (void)state;
    char buf[1024];
    snprintf(buf, sizeof buf, "%s%s}", good_head, good_net);
    cs_error err;
    cs_surface *s = cs_surface_parse(buf, "s.json", &err);
    assert_non_null(s);
    cs_surface_destroy(&s);
    static const struct {
        const char *head, *net, *extra;
        cs_status st;
        const char *message;
    } cases[] = {
        {"{\"degree_u\": 1", NULL, "", CS_ERR_PARSE, "s.json: format: required field is missing"},
        {"{\"format\": \"cshell.design/1\"", NULL, "", CS_ERR_PARSE,
         "s.json: format: unsupported format 'cshell.design/1' (expected 'cshell.surface/1')"},
        {NULL, NULL, ", \"colour\": 1", CS_ERR_PARSE, "s.json: colour: unknown key (allowed: format, name, description, degree_u, degree_v, knots_u, knots_v, control_points, weights)"},
        {"{\"format\": \"cshell.surface/1\", \"degree_u\": 0, \"degree_v\": 1", NULL, "", CS_ERR_INVALID,
         "s.json: degree_u: 0 is outside [1, 9]"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0]]]",
         "", CS_ERR_INVALID, "s.json: control_points[1]: has 1 entries, but row 0 has 2 (one per control point along u)"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1]]]",
         "", CS_ERR_INVALID, "s.json: control_points[1][1]: expected 3 numbers, got 2"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": [[[0,0,0],[1,0,0]]]", "",
         CS_ERR_INVALID, "s.json: control_points: has 1 rows of control points: needs 2..10000"},
        {NULL, ", \"knots_u\": [0, 0.5, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1,1]]]",
         "", CS_ERR_INVALID, "s.json: knots_u: has 3 knots, but degree_u 1 with 2 control points along u needs 4 (control "
                             "points + degree + 1)"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0.5, 0.75, 1], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1,1]]]",
         "", CS_ERR_INVALID, "s.json: knots_v[1]: is 0.5, but the domain must start at 0 (knot p = 1)"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 0.5], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1,1]]]",
         "", CS_ERR_INVALID, "s.json: knots_v[3]: 0.5 is below the knot before it (1)"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, \"1\"], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1,1]]]",
         "", CS_ERR_PARSE, "s.json: knots_v[3]: expected a number, got a string"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1e200,1]]]",
         "", CS_ERR_INVALID, "s.json: control_points[1][1]: coordinate 1e+200 is not finite or beyond 1e150"},
        {NULL, NULL, ", \"weights\": [[1, 1], [1, -2]]", CS_ERR_INVALID, "s.json: weights[1][1]: -2 is outside [1e-100, 1e100]"},
        {NULL, NULL, ", \"weights\": [[1, 1]]", CS_ERR_INVALID,
         "s.json: weights: has 1 rows, but control_points has 2 (one per control point along v)"},
        {NULL, NULL, ", \"weights\": [[1, 1], [1, 1, 1]]", CS_ERR_INVALID,
         "s.json: weights[1]: has 3 entries, but each row of control_points has 2 (one per control point along u)"},
        {"{\"format\": \"cshell.surface/1\", \"degree_u\": 2, \"degree_v\": 1", NULL, "", CS_ERR_INVALID,
         "s.json: control_points: has 2 control points along u (per row), but degree_u 2 needs at least 3"},
        {NULL, ", \"knots_u\": [0, 0, 1, 1], \"knots_v\": [0, 0, 1, 1], \"control_points\": {}", "", CS_ERR_PARSE,
         "s.json: control_points: expected an array, got an object"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        snprintf(buf, sizeof buf, "%s%s%s}", cases[k].head ? cases[k].head : good_head,
                 cases[k].net ? cases[k].net : good_net, cases[k].extra);
        expect_error(buf, cases[k].st, cases[k].message);
    }
    expect_error("{\"format\": \"cshell.surface/1\",\n  \"degree_u\" 1}", CS_ERR_PARSE,
                 "s.json: line 2, column 14: ':' expected near '1'");
}

/* The reader, the formatter and the writer report out of memory and leak nothing. */
static void surface_file_allocation(void **state)
{
    (void)state;
    cs_error err;
    cs_surface_shape_def d = cs_surface_shape_def_default(CS_SURFACE_VAULT);
    cs_surface *s = cs_surface_shape(&d, NULL, &err);
    char *text = cs_surface_format_text(s, "v", "a vault", &err);
    char path[512];
    test_tmpdir_path("oom.json", path, sizeof path);
    for (int which = 0; which < 3; ++which) {
        cs_alloc_stats s0 = cs_alloc_stats_get();
        test_alloc_install();
        test_alloc_fail_at(0);
        long n = 0;
        for (long k = 0;; ++k) {
            test_alloc_fail_at(k);
            cs_error_clear(&err);
            bool ok;
            if (which == 0) {
                cs_surface *b = cs_surface_parse(text, "v.json", &err);
                ok = b != NULL;
                cs_surface_destroy(&b);
            } else if (which == 1) {
                char *t = cs_surface_format_text(s, "v", "a vault", &err);
                ok = t != NULL;
                cs_free(t);
            } else {
                ok = cs_surface_write(s, "v", "a vault", path, &err) == CS_OK;
                if (!ok) assert_int_equal(test_tmpdir_count("oom.json"), 0);
                remove(path);
            }
            if (k == 0) {
                assert_true(ok);
                n = test_alloc_calls();
                continue;
            }
            if (k > n) break;
            if (ok) fail_msg("allocation %ld of %ld failed, but the call succeeded", k, n);
            assert_int_equal(err.status, CS_ERR_NOMEM);
            assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
        }
        test_alloc_uninstall();
        printf("    %s: %ld allocations, each failure reported\n", which == 0 ? "reader" : which == 1 ? "formatter" : "writer", n);
    }
    cs_free(text);
    cs_surface_destroy(&s);
}

int test_surface_format_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(surface_file_round_trip),
        cmocka_unit_test(surface_file_errors),
        cmocka_unit_test(surface_file_allocation),
    };
    return cmocka_run_group_tests_name("surface_format", tests, test_tmpdir_setup, test_tmpdir_teardown);
}
