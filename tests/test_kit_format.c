/* cshell.kit/1 files (cshell/kit_format.h): a kit read back as cshell kit writes it (degrees to
 * radians, the parts in the projection's layout), and one clear error per malformed field. */
#include "test_util.h"

#include <string.h>

#include "../fuzz/fuzz.h"
#include "cshell/io.h"
#include "cshell/kit_format.h"

#define SEED "fuzz/corpus/kit/small.json"

static void kit_format_reads_the_parts(void **state)
{
    (void)state;
    cs_error err;
    cs_kit_file *f = cs_kit_file_load(SEED, &err);
    if (!f) fail_msg("%s", err.message);
    assert_int_equal(cs_kit_file_nparts(f, CS_KIT_LINEAR), 2);
    assert_int_equal(cs_kit_file_nparts(f, CS_KIT_END), 1);
    assert_int_equal(cs_kit_file_nparts(f, CS_KIT_ANGULAR), 2);
    assert_int_equal(cs_kit_file_nvalues(f), 7);
    assert_int_equal(cs_kit_file_ndesigns(f), 1);
    assert_true(cs_kit_file_length_scale(f) == 0.04);
    const double *v = cs_kit_file_values(f);
    const double expect[7] = {0.03, 0.045, 0.04, 0.04, 0.05, 12.5 * CS_PI / 180, 0};
    for (int i = 0; i < 7; ++i) assert_true(v[i] == expect[i]);
    assert_true(cs_kit_file_parts(f, CS_KIT_ANGULAR) == v + 5);
    assert_true(cs_kit_file_written(f, CS_KIT_ANGULAR)[0] == 12.5);
    assert_int_equal(cs_kit_file_counts(f, CS_KIT_LINEAR)[0], 1);
    assert_int_equal(cs_kit_file_counts(f, CS_KIT_ANGULAR)[1], 0);
    cs_kit_file_destroy(&f);
    assert_null(f);
    /* the fuzz harness on the seed: projected onto the kit, exactly its parts */
    size_t n = 0;
    char *text = cs_read_file(SEED, &n, &err);
    assert_non_null(text);
    csi_fuzz_kit((const uint8_t *)text, n);
    cs_free(text);
    assert_null(cs_kit_file_load("tests/data/nope.json", &err));
    assert_int_equal(err.status, CS_ERR_IO);
}

/* Replace the first occurrence of from in the seed by to and read it: the status and a message with want. */
static void broken(const char *seed, const char *from, const char *to, cs_status st, const char *want)
{
    const char *at = strstr(seed, from);
    if (!at) fail_msg("'%s' not in the seed", from);
    size_t n = strlen(seed) + strlen(to) + 1;
    char *text = cs_malloc(n);
    snprintf(text, n, "%.*s%s%s", (int)(at - seed), seed, to, at + strlen(from));
    cs_error err;
    cs_kit_file *f = cs_kit_file_parse(text, "k.json", &err);
    if (f) fail_msg("'%s' -> '%s' was read", from, to);
    if (err.status != st || !strstr(err.message, want))
        fail_msg("'%s' -> '%s': status %d, '%s' (expected %d, '%s')", from, to, (int)err.status, err.message, (int)st,
                 want);
    printf("    %s\n", err.message);
    cs_free(text);
}

static void kit_format_errors_name_the_field(void **state)
{
    (void)state;
    cs_error err;
    size_t n = 0;
    char *seed = cs_read_file(SEED, &n, &err);
    assert_non_null(seed);
    broken(seed, "cshell.kit/1", "cshell.kit/2", CS_ERR_PARSE, "k.json: format: unsupported format");
    broken(seed, "\"length_scale\": 0.04", "\"length_scale\": 0", CS_ERR_INVALID, "length_scale");
    broken(seed, "\"length_scale\": 0.04,", "", CS_ERR_PARSE, "length_scale");
    broken(seed, "[0.03, 0.045]", "[0.045, 0.03]", CS_ERR_INVALID, "linear_parts[0].values: the shorter length comes first");
    broken(seed, "[0.03, 0.045]", "[0.03]", CS_ERR_INVALID, "linear_parts[0].values");
    broken(seed, "[0.05]", "[-0.05]", CS_ERR_INVALID, "end_parts[0].values: length -0.05 is not positive");
    broken(seed, "[12.5]", "[181]", CS_ERR_INVALID, "angular_parts_deg[0].values: 181 is not an unsigned angle");
    broken(seed, "\"end_parts\"", "\"end_part\"", CS_ERR_PARSE, "end_part");
    broken(seed, "\"part\": 0, \"mirrored\": true", "\"part\": 2, \"mirrored\": true", CS_ERR_INVALID,
           "designs[0].elements[0].part: 2 is out of range (the kit has 2 linear parts)");
    broken(seed, "\"kind\": \"end\"", "\"kind\": \"bent\"", CS_ERR_INVALID, "designs[0].elements[1].kind");
    broken(seed, "\"segment\": 0", "\"joint\": 0", CS_ERR_PARSE, "designs[0].elements[2].segment");
    broken(seed, "{\"count\": 1, \"values\": [0.05]}", "{\"count\": 2, \"values\": [0.05]}", CS_ERR_INVALID,
           "end_parts[0].count: 2, but the designs' elements use it 1 times");
    broken(seed, "\"mirrored\": true", "\"mirrored\": 1", CS_ERR_PARSE, "designs[0].elements[0].mirrored");
    broken(seed, "\"deviation\": 0.03", "\"deviation\": -0.03", CS_ERR_INVALID, "designs[0].deviation");
    broken(seed, "}\n  ]\n}", "}\n  ]", CS_ERR_PARSE, "k.json");
    cs_free(seed);
}

/* The structure family of a kit's designs: C-shells without a structure key, orthogonal grids with
 * theirs and their own numbers, none without designs; a kit mixing them or a grid with a C-shell's
 * numbers is refused, naming the field. */
static void kit_format_structure_of_the_designs(void **state)
{
    (void)state;
    cs_error err;
    char *seed = cs_read_file(SEED, NULL, &err);
    assert_non_null(seed);
    cs_kit_file *f = cs_kit_file_parse(seed, "k.json", &err);
    if (!f) fail_msg("%s", err.message);
    assert_string_equal(cs_kit_file_structure(f), "cshell");
    cs_kit_file_destroy(&f);
    const char *shell = "\"rest_energy\": 0.001,\n      \"deployed_energy\": 0.2,";
    const char *grid = "\"structure\": \"orthogonal\", \"F_start\": 1.0, \"F\": 0.9, \"energy_term\": 0.8, "
                       "\"target_term\": 0.1, \"energy\": 0.2,";
    char *at = strstr(seed, shell);
    assert_non_null(at);
    size_t n = strlen(seed) + strlen(grid) + 1;
    char *text = cs_malloc(n);
    snprintf(text, n, "%.*s%s%s", (int)(at - seed), seed, grid, at + strlen(shell));
    if (!(f = cs_kit_file_parse(text, "k.json", &err))) fail_msg("%s", err.message);
    assert_string_equal(cs_kit_file_structure(f), "orthogonal");
    assert_int_equal(cs_kit_file_ndesigns(f), 1);
    cs_kit_file_destroy(&f);
    broken(text, "\"energy\": 0.2,", "\"deployed_energy\": 0.2,", CS_ERR_PARSE, "designs[0].deployed_energy");
    broken(text, "\"F\": 0.9", "\"F\": -0.9", CS_ERR_INVALID, "designs[0].F: -0.9 is negative");
    broken(text, "\"orthogonal\"", "\"hexagonal\"", CS_ERR_INVALID, "designs[0].structure");
    /* a second design of the other family */
    const char *end = "\n    }\n  ]";
    at = strstr(text, end);
    assert_non_null(at);
    const char *second = "\n    },\n    {\"file\": \"b.json\", \"elements\": []}\n  ]";
    n = strlen(text) + strlen(second) + 1;
    char *mixed = cs_malloc(n);
    snprintf(mixed, n, "%.*s%s%s", (int)(at - text), text, second, at + strlen(end));
    assert_null(cs_kit_file_parse(mixed, "k.json", &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    if (!strstr(err.message, "designs[1].structure: a cshell design in a kit of orthogonal designs"))
        fail_msg("%s", err.message);
    printf("    %s\n", err.message);
    cs_free(mixed), cs_free(text);
    /* no designs: no family */
    at = strstr(seed, ",\n  \"designs\"");
    assert_non_null(at);
    snprintf(at, strlen(at) + 1, "\n}\n");
    if (!(f = cs_kit_file_parse(seed, "k.json", &err))) fail_msg("%s", err.message);
    assert_null(cs_kit_file_structure(f));
    cs_kit_file_destroy(&f);
    cs_free(seed);
}

int test_kit_format_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(kit_format_reads_the_parts),
        cmocka_unit_test(kit_format_errors_name_the_field),
        cmocka_unit_test(kit_format_structure_of_the_designs),
    };
    return cmocka_run_group_tests_name("kit_format", tests, NULL, NULL);
}
