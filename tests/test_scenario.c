/* Tests of the scenario format (validation messages, loading, solving, the result file),
 * the atomic writer and the PNG pictures. Scenario texts are written with ' for " to keep
 * them readable; cs_test_json() swaps the quotes. */
#include "test_util.h"
#include "test_alloc.h"
#include "test_tmpdir.h"

#include <jansson.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cshell/cshell.h"

#define HEAD                                                                                       \
    "{'format': 'cshell.scenario/1',"                                                              \
    " 'materials': {'steel': {'E': 2.1e11, 'nu': 0.3, 'density': 7850}},"                          \
    " 'sections': {'strip': {'type': 'rectangle', 'width': 0.02, 'height': 0.002}},"
#define LINE "'line': {'from': [0, 0, 0], 'to': [1, 0, 0], 'edges': 40}"
/* One rod 'beam' of 41 vertices with the given extra fields. */
#define ROD(extra)                                                                                 \
    HEAD " 'rods': [{'name': 'beam', " LINE ", 'material': 'steel', 'section': 'strip'" extra "}]" \
                                                                                              "}"

/* The text with every ' turned into ". */
static char *cs_test_json(const char *text)
{
    char *s = cs_strdup(text);
    for (char *c = s; *c; ++c)
        if (*c == '\'') *c = '"';
    return s;
}

static cs_scenario *cs_test_parse(const char *text, cs_error *err)
{
    char *json = cs_test_json(text);
    cs_scenario *s = cs_scenario_parse(json, "test.json", err);
    cs_free(json);
    return s;
}

/* ---------------------------------------------------------------------------------- */
/* Validation: each bad input gives its status and a message naming the field. */

typedef struct cs_bad_case {
    const char *label;
    const char *text;
    cs_status status;
    const char *message; /* substring of the error message */
} cs_bad_case;

static const cs_bad_case cs_bad_cases[] = {
    {"malformed JSON", "{'format': 'cshell.scenario/1',\n 'rods': [}", CS_ERR_PARSE,
     "test.json: line 2, column"},
    {"duplicate key", "{'format': 'cshell.scenario/1', 'format': 'x'}", CS_ERR_PARSE, "duplicate"},
    {"top level not an object", "[1, 2]", CS_ERR_PARSE,
     "test.json: expected an object, got an array"},
    {"unknown format", "{'format': 'cshell.result/1'}", CS_ERR_PARSE,
     "test.json: format: unsupported format 'cshell.result/1'"},
    {"missing format", "{'rods': []}", CS_ERR_PARSE, "format: required field is missing"},
    {"missing rods", HEAD " 'name': 'x'}", CS_ERR_PARSE, "rods: required field is missing"},
    {"empty rods", HEAD " 'rods': []}", CS_ERR_INVALID, "rods: must contain at least one rod"},
    {"unknown top-level key", "{'format': 'cshell.scenario/1', 'gravit': [0, 0, -9.81]}",
     CS_ERR_PARSE, "test.json: gravit: unknown key (did you mean 'gravity'?)"},
    {"missing material", HEAD " 'rods': [{'name': 'beam', " LINE ", 'section': 'strip'}]}",
     CS_ERR_PARSE, "rods[0].material: required field is missing"},
    {"wrong type",
     HEAD " 'rods': [{'name': 'beam', 'line': {'from': [0, 0, 0], 'to': [1, 0, 0], "
          "'edges': '40'}, 'material': 'steel', 'section': 'strip'}]}",
     CS_ERR_PARSE, "rods[0].line.edges: expected an integer, got a string"},
    {"unknown material",
     HEAD " 'rods': [{'name': 'beam', " LINE ", 'material': 'stel', "
          "'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].material: unknown material 'stel' (defined: steel)"},
    {"unknown section",
     HEAD " 'rods': [{'name': 'beam', " LINE ", 'material': 'steel', "
          "'section': 'strp'}]}",
     CS_ERR_INVALID, "rods[0].section: unknown section 'strp'"},
    {"non-positive E",
     "{'format': 'cshell.scenario/1', 'materials': {'steel': {'E': 0, 'nu': 0.3}}}", CS_ERR_INVALID,
     "materials.steel.E: must be > 0"},
    {"non-positive density",
     "{'format': 'cshell.scenario/1', 'materials': {'steel': {'E': 1e9, 'nu': 0.3, "
     "'density': -1}}}",
     CS_ERR_INVALID, "materials.steel.density: must be > 0"},
    {"nu out of range",
     "{'format': 'cshell.scenario/1', 'materials': {'steel': {'E': 1e9, 'nu': 0.5}}}",
     CS_ERR_INVALID, "materials.steel.nu: 0.5 is outside (-1, 0.5)"},
    {"nu and G",
     "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 1e9, 'nu': 0.3, "
     "'G': 1e8}}}",
     CS_ERR_PARSE, "materials.m: give exactly one of 'nu'"},
    {"infinite number",
     "{'format': 'cshell.scenario/1', 'materials': {'steel': {'E': 1e999, 'nu': 0.3}}}",
     CS_ERR_PARSE, "test.json: line 1"},
    {"non-positive width",
     "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 1e9, 'nu': 0.3}}, "
     "'sections': {'s': {'type': 'rectangle', 'width': 0, 'height': 0.01}}}",
     CS_ERR_INVALID, "sections.s.width: must be > 0"},
    {"key of another section type",
     "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 1e9, 'nu': 0.3}}, "
     "'sections': {'s': {'type': 'rectangle', 'width': 0.01, 'height': 0.01, "
     "'thickness': 0.001}}}",
     CS_ERR_PARSE, "sections.s.thickness: unknown key"},
    {"L without thickness",
     "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 1e9, 'nu': 0.3}}, "
     "'sections': {'L': {'type': 'L', 'width': 0.03, 'height': 0.03}}}",
     CS_ERR_PARSE, "sections.L.thickness: required field is missing"},
    {"unknown section type",
     "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 1e9, 'nu': 0.3}}, "
     "'sections': {'s': {'type': 'circle', 'width': 0.01}}}",
     CS_ERR_INVALID,
     "sections.s.type: 'circle' is not one of 'rectangle', 'ellipse', 'L' or "
     "'polygon'"},
    {"polygon point with 3 numbers",
     "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 1e9, 'nu': 0.3}}, "
     "'sections': {'p': {'type': 'polygon', 'points': [[0, 0], [1, 0], [0, 1, 2]]}}}",
     CS_ERR_INVALID, "sections.p.points[2]: expected 2 numbers, got 3"},
    {"one point",
     HEAD " 'rods': [{'name': 'beam', 'points': [[0, 0, 0]], 'material': 'steel', "
          "'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].points: needs at least 2 points, got 1"},
    {"zero-length edge",
     HEAD " 'rods': [{'name': 'beam', 'points': [[0, 0, 0], [1, 0, 0], "
          "[1, 0, 0], [2, 0, 0]], 'material': 'steel', 'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].points: edge 1 of rod 'beam' has zero length"},
    {"two shapes",
     HEAD " 'rods': [{'name': 'beam', 'points': [[0, 0, 0], [1, 0, 0]], " LINE
          ", 'material': 'steel', 'section': 'strip'}]}",
     CS_ERR_PARSE, "rods[0]: give exactly one of 'points', 'line' or 'arc'"},
    {"vertex out of range",
     ROD(", 'supports': [{'type': 'clamp', 'end': 'start'}, {'type': 'pin', 'vertex': 57}]"),
     CS_ERR_INVALID,
     "test.json: rods[0].supports[1].vertex: 57 is out of range (rod 'beam' has "
     "41 vertices)"},
    {"negative vertex", ROD(", 'loads': [{'type': 'force', 'vertex': -1, 'value': [0, 0, 1]}]"),
     CS_ERR_INVALID, "rods[0].loads[0].vertex: -1 is out of range"},
    {"wrong vector length", ROD(", 'loads': [{'type': 'force', 'vertex': 40, 'value': [0, -1]}]"),
     CS_ERR_INVALID, "rods[0].loads[0].value: expected 3 numbers, got 2"},
    {"number in a vector is a string",
     ROD(", 'loads': [{'type': 'force', 'vertex': 40, 'value': [0, 'a', 1]}]"), CS_ERR_PARSE,
     "rods[0].loads[0].value[1]: expected a number, got a string"},
    {"unknown key with hint", ROD(", 'supports': [{'type': 'clamp', 'ned': 'start'}]"),
     CS_ERR_PARSE, "rods[0].supports[0].ned: unknown key (did you mean 'end'?)"},
    {"unknown key with list", ROD(", 'supports': [{'type': 'clamp', 'side': 'start'}]"),
     CS_ERR_PARSE, "rods[0].supports[0].side: unknown key (allowed: type, end)"},
    {"unknown support type", ROD(", 'supports': [{'type': 'hinge', 'vertex': 0}]"), CS_ERR_INVALID,
     "rods[0].supports[0].type: 'hinge' is not one of"},
    {"bad end", ROD(", 'supports': [{'type': 'clamp', 'end': 'middle'}]"), CS_ERR_INVALID,
     "rods[0].supports[0].end: 'middle' is not one of 'start' or 'end'"},
    {"bad components", ROD(", 'supports': [{'type': 'pin', 'vertex': 3, 'components': 'xx'}]"),
     CS_ERR_INVALID, "rods[0].supports[0].components: 'xx' must be letters"},
    {"displacement collapses an edge",
     ROD(", 'supports': [{'type': 'displacement', 'vertex': 40, 'value': [-0.025, 0, 0]}]"),
     CS_ERR_INVALID,
     "rods[0].supports[0]: the displacement makes edge 39 of rod 'beam' "
     "zero-length"},
    {"duplicate rod name",
     HEAD " 'rods': [{'name': 'beam', " LINE ", 'material': 'steel', 'section': 'strip'},"
          " {'name': 'beam', " LINE ", 'material': 'steel', 'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[1].name: 'beam' is already the name of rods[0]"},
    {"edge_sections length",
     HEAD " 'rods': [{'name': 'beam', " LINE ", 'material': 'steel', "
          "'edge_sections': ['strip', 'strip']}]}",
     CS_ERR_INVALID, "rods[0].edge_sections: expected 40 names (one per edge), got 2"},
    {"edge_sections unknown name",
     HEAD " 'rods': [{'name': 'beam', 'points': [[0, 0, 0], [1, 0, 0], [2, 0, 0]], "
          "'material': 'steel', 'edge_sections': ['strip', 'wide']}]}",
     CS_ERR_INVALID, "rods[0].edge_sections[1]: unknown section 'wide'"},
    {"section and edge_sections",
     HEAD " 'rods': [{'name': 'beam', " LINE ", 'material': 'steel', 'section': 'strip', "
          "'edge_sections': []}]}",
     CS_ERR_PARSE, "rods[0]: give exactly one of 'section' and 'edge_sections'"},
    {"d2 parallel to the first edge", ROD(", 'd2': [2, 0, 0]"), CS_ERR_INVALID,
     "rods[0].d2: is parallel to the first edge"},
    {"rest_twist length", ROD(", 'rest_twist': [0.1, 0.2]"), CS_ERR_INVALID,
     "rods[0].rest_twist: expected 39 numbers, got 2"},
    {"initial points count", ROD(", 'initial': {'points': [[0, 0, 0], [1, 0, 0]]}"), CS_ERR_INVALID,
     "rods[0].initial.points: expected 41 points (one per vertex of rod 'beam'), "
     "got 2"},
    {"gravity needs density",
     "{'format': 'cshell.scenario/1', 'gravity': [0, 0, -9.81], "
     "'materials': {'m': {'E': 1e9, 'nu': 0.3}}, "
     "'sections': {'s': {'type': 'rectangle', 'width': 0.01, 'height': 0.01}}, "
     "'rods': [{'name': 'r', " LINE ", 'material': 'm', 'section': 's'}]}",
     CS_ERR_INVALID, "rods[0].material: material 'm' has no density, which gravity needs"},
    {"solver iterations", HEAD " 'solver': {'max_iterations': 0}, 'rods': []}", CS_ERR_INVALID,
     "solver.max_iterations: 0 is outside [1, 1000000]"},
    /* loads beyond 1000 E·A (8.4e6 N for the steel strip): their energy or gradient would
     * overflow long before any meaningful equilibrium */
    {"force far beyond the strain bound", ROD(", 'loads': [{'type': 'force', 'vertex': 40, 'value': [0, 0, -1e200]}]"),
     CS_ERR_INVALID, "rods[0].loads[0].value: |F| = 1e+200 N is too large for rod 'beam': more than 1000 times "
                     "its smallest axial stiffness E·A = 8.4e+06 N (an axial strain of 1.19e+193)"},
    {"force -1e308", ROD(", 'loads': [{'type': 'force', 'vertex': 40, 'value': [0, 0, -1e308]}]"), CS_ERR_INVALID,
     "rods[0].loads[0].value: |F| = 1e+308 N is too large"},
    {"second force just over the bound",
     ROD(", 'loads': [{'type': 'force', 'vertex': 40, 'value': [0, 0, -3]}, "
         "{'type': 'force', 'vertex': 20, 'value': [8.5e9, 0, 0]}]"),
     CS_ERR_INVALID, "rods[0].loads[1].value: |F| = 8.5e+09 N is too large for rod 'beam': more than 1000 times"},
    {"weight beyond the strain bound",
     "{'format': 'cshell.scenario/1', 'gravity': [0, 0, -1e300], "
     "'materials': {'m': {'E': 1e9, 'nu': 0.3, 'density': 1000}}, "
     "'sections': {'s': {'type': 'rectangle', 'width': 0.01, 'height': 0.01}}, "
     "'rods': [{'name': 'r', " LINE ", 'material': 'm', 'section': 's'}]}",
     CS_ERR_INVALID, "test.json: gravity: the weight = 1e+299 N is too large for rod 'r'"},
    {"rod end at 1e300", HEAD " 'rods': [{'name': 'beam', 'line': {'from': [0, 0, 0], 'to': [1e300, 0, 0], "
                              "'edges': 40}, 'material': 'steel', 'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].line: vertex 1 of rod 'beam' has x = 2.5e+298 m, beyond the ±1e+100 m allowed"},
    {"point beyond the coordinate bound",
     HEAD " 'rods': [{'name': 'beam', 'points': [[0, 0, 0], [1, 0, 0], [1, -2e100, 0]], 'material': 'steel', "
          "'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].points: vertex 2 of rod 'beam' has y = -2e+100 m"},
    {"displacement beyond the coordinate bound",
     ROD(", 'supports': [{'type': 'displacement', 'vertex': 40, 'value': [0, 0, 1e150]}]"), CS_ERR_INVALID,
     "rods[0].supports[0].value: vertex 40 of rod 'beam' has z = 1e+150 m"},
    {"arc span",
     HEAD " 'rods': [{'name': 'a', 'arc': {'center': [0, 0, 0], 'radius': 1, "
          "'start_deg': 10, 'end_deg': 10, 'edges': 8}, 'material': 'steel', "
          "'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].arc.end_deg: the arc must span"},
    /* closed rods (rings) and couples */
#define RING(pts, extra)                                                                           \
    HEAD " 'rods': [{'name': 'ring', 'closed': true, 'points': " pts ", 'material': 'steel', "     \
         "'section': 'strip'" extra "}]}"
#define SQUARE "[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]"
    {"closed rod of two points", RING("[[0, 0, 0], [1, 0, 0]]", ""), CS_ERR_INVALID,
     "rods[0].points: needs at least 3 points, got 2"},
    {"closed rod repeating its first point", RING("[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0]]", ""),
     CS_ERR_INVALID, "rods[0].points: the last point of closed rod 'ring' repeats the first"},
    {"closed rod not a boolean", ROD(", 'closed': 1"), CS_ERR_PARSE, "rods[0].closed: expected a boolean"},
    {"closed line", ROD(", 'closed': true"), CS_ERR_INVALID, "rods[0].line: a straight line cannot be closed"},
    {"closed arc of two edges",
     HEAD " 'rods': [{'name': 'a', 'closed': true, 'arc': {'center': [0, 0, 0], 'radius': 1, "
          "'start_deg': 0, 'end_deg': 360, 'edges': 2}, 'material': 'steel', 'section': 'strip'}]}",
     CS_ERR_INVALID, "rods[0].arc.edges: 2 is outside [3, 1000000]"},
    {"clamp on a closed rod", RING(SQUARE, ", 'supports': [{'type': 'clamp', 'end': 'start'}]"), CS_ERR_INVALID,
     "rods[0].supports[0].type: 'clamp' holds an end, and closed rod 'ring' has none"},
    {"twist on a closed rod", RING(SQUARE, ", 'supports': [{'type': 'twist', 'end': 'end', 'angle_deg': 90}]"),
     CS_ERR_INVALID, "rods[0].supports[0].type: 'twist' holds an end, and closed rod 'ring' has none"},
    {"closed rod's edge sections",
     HEAD " 'rods': [{'name': 'ring', 'closed': true, 'points': " SQUARE ", 'material': 'steel', "
          "'edge_sections': ['strip', 'strip', 'strip']}]}",
     CS_ERR_INVALID, "rods[0].edge_sections: expected 4 names (one per edge), got 3"},
    {"closed rod's rest twists", RING(SQUARE, ", 'rest_twist': [0, 0]"), CS_ERR_INVALID,
     "rods[0].rest_twist: expected 4 numbers, got 2"},
    {"couple without value", ROD(", 'loads': [{'type': 'couple', 'vertex': 40}]"), CS_ERR_PARSE,
     "rods[0].loads[0].value: required field is missing"},
    {"couple vertex out of range", ROD(", 'loads': [{'type': 'couple', 'vertex': 41, 'value': [0, 0, 1]}]"),
     CS_ERR_INVALID, "rods[0].loads[0].vertex: 41 is out of range"},
    {"couple far beyond the bound", ROD(", 'loads': [{'type': 'couple', 'vertex': 40, 'value': [0, 1e300, 0]}]"),
     CS_ERR_INVALID, "rods[0].loads[0].value: |M| = 1e+300 N m is too large for rod 'beam'"},
    {"unknown load type", ROD(", 'loads': [{'type': 'moment', 'vertex': 40, 'value': [0, 0, 1]}]"),
     CS_ERR_INVALID, "rods[0].loads[0].type: 'moment' is not one of 'force' or 'couple'"},
};

static void cs_check_bad(const char *label, const char *text, cs_status status, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_scenario *s = cs_test_parse(text, &err);
    printf("    %-32s -> %s\n", label, err.message);
    if (s) fail_msg("%s: loaded although it should fail", label);
    if (err.status != status)
        fail_msg("%s: status %s, expected %s", label, cs_status_name(err.status),
                 cs_status_name(status));
    if (!strstr(err.message, message))
        fail_msg("%s: message '%s' lacks '%s'", label, err.message, message);
    if (strchr(err.message, '\n')) fail_msg("%s: message has more than one line", label);
}

static void scenario_validation_errors_name_the_field(void **state)
{
    (void)state;
    for (size_t k = 0; k < sizeof cs_bad_cases / sizeof cs_bad_cases[0]; ++k) {
        const cs_bad_case *c = &cs_bad_cases[k];
        cs_check_bad(c->label, c->text, c->status, c->message);
    }
}

/* The load bound is 1000 E·A (8.4e9 N for the strip): just below it the scenario loads (and
 * solves: stretched by a strain of about 990, its energy and gradient stay finite). */
static void scenario_load_just_below_the_bound_solves(void **state)
{
    (void)state;
    cs_error err;
    cs_error_clear(&err);
    cs_scenario *s = cs_test_parse(ROD(", 'supports': [{'type': 'clamp', 'end': 'start'}], "
                                       "'loads': [{'type': 'force', 'vertex': 40, 'value': [8.3e9, 0, 0]}]"),
                                   &err);
    if (!s) fail_msg("%s", err.message);
    cs_scenario_result *r = cs_scenario_solve(cs_scenario_definition(s), NULL, &err);
    if (!r) fail_msg("%s", err.message);
    const cs_scenario_rod_result *rod = cs_scenario_result_rod(r, 0);
    assert_int_equal(rod->report.status, CS_OK);
    assert_true(isfinite(rod->total_energy) && isfinite(rod->report.grad_norm));
    /* the clamp holds vertices 0 and 1; the other 39 edges of 25 mm stretch by 1 + F/(E A) */
    double strain = 8.3e9 / (2.1e11 * 0.02 * 0.002), tip = 0.025 + 39 * 0.025 * (1 + strain);
    CS_CHECK_REL("tip of the strip pulled at 8.3e9 N vs 1 + F/(EA)", fabs(rod->points[3 * 40] - tip) / tip, 1e-12);
    cs_scenario_result_destroy(&r);
    cs_scenario_destroy(&s);
}

static void scenario_missing_file_is_an_io_error(void **state)
{
    (void)state;
    cs_error err;
    cs_error_clear(&err);
    assert_null(cs_scenario_load("/nonexistent/scenario.json", &err));
    assert_int_equal(err.status, CS_ERR_IO);
    assert_non_null(strstr(err.message, "/nonexistent/scenario.json: cannot open"));
}

/* ---------------------------------------------------------------------------------- */
/* A valid scenario */

static void scenario_valid_scenario_loads(void **state)
{
    (void)state;
    const char *text =
        "{'format': 'cshell.scenario/1', 'description': 'two rods',"
        " 'materials': {'steel': {'E': 2e11, 'nu': 0.25, 'density': 7850, 'yield_stress': 3.5e8},"
        "               'wood': {'E': 1e10, 'G': 6e8}},"
        " 'sections': {'strip': {'type': 'rectangle', 'width': 0.02, 'height': 0.002}},"
        " 'solver': {'max_iterations': 7, 'tolerance': 1e-9, 'abs_tolerance': 1e-11},"
        " 'rods': [{'name': 'beam', " LINE ", 'material': 'steel', 'section': 'strip',"
        "           'd2': [0, 0, 1],"
        "           'supports': [{'type': 'clamp', 'end': 'start'},"
        "                        {'type': 'twist', 'end': 'end', 'angle_deg': 90},"
        "                        {'type': 'pin', 'vertex': 20, 'components': 'zx'}],"
        "           'loads': [{'type': 'force', 'vertex': 20, 'value': [0, 0, -1]}]},"
        "          {'name': 'arc', 'arc': {'center': [1, 2, 3], 'radius': 2, 'start_deg': 0,"
        "           'end_deg': 90, 'edges': 10}, 'material': 'wood', 'section': 'strip',"
        "           'rest_twist': 0.01,"
        "           'supports': [{'type': 'displacement', 'vertex': 10, 'value': [0, 0, 0.5]}]}]}";
    cs_error err;
    cs_error_clear(&err);
    cs_scenario *s = cs_test_parse(text, &err);
    if (!s) fail_msg("%s", err.message);
    assert_string_equal(cs_scenario_name(s), "test");
    assert_int_equal(cs_scenario_rod_count(s), 2);
    cs_newton_def nd = cs_scenario_newton_def(s);
    assert_int_equal(nd.max_iter, 7);
    assert_true(nd.gtol_rel == 1e-9 && nd.gtol_abs == 1e-11);

    const cs_scenario_rod *beam = cs_scenario_rod_at(s, 0);
    assert_string_equal(beam->name, "beam");
    assert_string_equal(beam->material, "steel");
    assert_true(beam->yield_stress == 3.5e8);
    assert_string_equal(beam->sections[39], "strip");
    assert_int_equal(beam->nv, 41);
    assert_int_equal(beam->nsupports, 3);
    assert_int_equal(beam->supports[1].kind, CS_SUPPORT_TWIST);
    assert_int_equal(beam->supports[1].end, 1);
    assert_true(fabs(beam->supports[1].angle - CS_PI / 2) < 1e-15);
    assert_int_equal(beam->supports[2].kind, CS_SUPPORT_PIN);
    assert_true(beam->supports[2].mask[0] && !beam->supports[2].mask[1] &&
                beam->supports[2].mask[2]);
    assert_int_equal(beam->nforces, 1);
    assert_true(beam->forces[0].vertex == 20 && beam->forces[0].value[2] == -1);
    assert_true(fabs(beam->rest_points[3 * 20] - 0.5) < 1e-15);
    /* the twist turns the last edge's angle in the initial state */
    assert_true(fabs(beam->initial[3 * 41 + 39] - CS_PI / 2) < 1e-15);
    /* EA = E A, B = E I, GJ = G J with G = E / (2 (1 + nu)) */
    const cs_rod_edge_props *e = cs_rod_edge(beam->rod, 0);
    CS_CHECK_REL("EA of the strip", fabs(e->EA - 2e11 * 0.02 * 0.002) / e->EA, 1e-12);
    CS_CHECK_REL("E I_vv of the strip", fabs(e->B[2] - 2e11 * 0.02 * 8e-9 / 12) / e->B[2], 1e-14);
    assert_true(e->GJ > 0 && e->GJ < 2e11 / 2.5 * 0.02 * 8e-9 / 3);
    CS_CHECK_REL("rhoA of the strip", fabs(e->rhoA - 7850 * 4e-5) / e->rhoA, 1e-12);

    const cs_scenario_rod *arc = cs_scenario_rod_at(s, 1);
    assert_int_equal(arc->nv, 11);
    assert_true(arc->yield_stress == 0); /* none given */
    const double *p = arc->rest_points;
    assert_true(fabs(p[0] - 3) < 1e-15 && fabs(p[1] - 2) < 1e-15 && fabs(p[2] - 3) < 1e-15);
    assert_true(fabs(p[30] - 1) < 1e-12 && fabs(p[31] - 4) < 1e-12);
    assert_true(fabs(arc->initial[32] - 3.5) < 1e-15); /* displaced in z */
    assert_true(cs_rod_edge(arc->rod, 0)->GJ < 6e8 * 0.02 * 8e-9 / 3);
    cs_scenario_destroy(&s);
    assert_null(s);
}

/* ---------------------------------------------------------------------------------- */
/* Solving and the result file */

/* Parse and solve text, failing the test on any error; *s gets the scenario. */
static cs_scenario_result *cs_test_solve(const char *text, const cs_scenario_solve_def *def,
                                         cs_scenario **s)
{
    cs_error err;
    cs_error_clear(&err);
    *s = cs_test_parse(text, &err);
    if (!*s) fail_msg("%s", err.message);
    cs_scenario_result *r = cs_scenario_solve(cs_scenario_definition(*s), def, &err);
    if (!r) fail_msg("%s", err.message);
    return r;
}

/* Small tip load on a clamped strip: the linear cantilever δ = P L³ / (3 E I). The clamp
 * holds the first edge, so the beam is effectively clamped half an edge in: L = 1 - h/2. */
static void scenario_cantilever_matches_beam_theory(void **state)
{
    (void)state;
    cs_scenario *s = NULL;
    cs_scenario_result *r =
        cs_test_solve(ROD(", 'd2': [0, 0, 1], 'supports': [{'type': 'clamp', 'end': 'start'}], "
                          "'loads': [{'type': 'force', 'vertex': 40, 'value': [0, 0, -0.01]}]"),
                      NULL, &s);
    assert_int_equal(cs_scenario_result_status(r), CS_OK);
    assert_true(cs_scenario_result_stable(r));
    const cs_scenario_rod_result *v = cs_scenario_result_rod(r, 0);
    double EI = 2.1e11 * 0.02 * 8e-9 / 12, L = 1 - 0.0125, P = 0.01;
    double tip = -v->points[3 * 40 + 2], expected = P * L * L * L / (3 * EI);
    CS_CHECK_REL("tip deflection vs P L^3 / (3 E I)", fabs(tip - expected) / expected, 1e-3);
    /* root stress M c / I at vertex 1, the first free vertex (x = h = 0.025), whose lever arm to
     * the load at x = 1 is 0.975; c = h/2 of the 2 mm strip */
    double arm = v->points[3 * 40] - v->points[3 * 1], sigma = P * arm * 0.001 / (0.02 * 8e-9 / 12);
    CS_CHECK_REL("lever arm of vertex 1 to the load", fabs(arm - 0.975) / 0.975, 1e-5);
    CS_CHECK_REL("max von Mises vs M c / I", fabs(v->max_von_mises - sigma) / sigma, 1e-7);
    /* the supports balance the load */
    double fz = 0;
    for (int64_t k = 0; k < v->nreactions; ++k)
        if (!v->reactions[k].is_torque) fz += v->reactions[k].value[2];
    CS_CHECK_REL("sum of reactions vs load", fabs(fz - P) / P, 1e-10);
    /* energy balance of a linear spring: elastic = -external / 2 */
    CS_CHECK_REL("elastic energy vs half the load work",
                 fabs(v->total_energy - 0.5 * v->external_energy) / fabs(v->external_energy), 3e-6);
    cs_scenario_result_destroy(&r);
    cs_scenario_destroy(&s);
}

/* A closed ring (no seam) pinched by two opposite forces P across a diameter: the diameter along
 * the loads shortens by (π/4 − 2/π) P R³/EI, the one across them grows by (2/π − 1/2) P R³/EI
 * (Roark's Formulas for Stress and Strain, 7th ed., Table 9.2 case 1; thin inextensible ring).
 * Rollers on the two symmetry axes hold it without reacting. 64 edges, P small (δ/R = 4e-5, below
 * the geometric nonlinearity); measured 1.8e-3 and 1.1e-3, 6.2e-4 and 3.5e-4 on 128 edges. */
static void scenario_closed_ring_matches_roark(void **state)
{
    (void)state;
    const char *text =
        "{'format': 'cshell.scenario/1', 'materials': {'steel': {'E': 2.1e11, 'nu': 0.3}},"
        " 'sections': {'sq': {'type': 'rectangle', 'width': 0.01, 'height': 0.01}},"
        " 'rods': [{'name': 'ring', 'closed': true, 'material': 'steel', 'section': 'sq', 'd2': [0, 0, 1],"
        "   'arc': {'center': [0, 0, 0], 'radius': 0.5, 'start_deg': 0, 'end_deg': 360, 'edges': 64},"
        "   'supports': [{'type': 'pin', 'vertex': 0, 'components': 'yz'},"
        "                {'type': 'pin', 'vertex': 32, 'components': 'yz'},"
        "                {'type': 'pin', 'vertex': 16, 'components': 'xz'},"
        "                {'type': 'pin', 'vertex': 48, 'components': 'x'}],"
        "   'loads': [{'type': 'force', 'vertex': 0, 'value': [-0.2, 0, 0]},"
        "             {'type': 'force', 'vertex': 32, 'value': [0.2, 0, 0]}]}]}";
    cs_scenario *s = NULL;
    cs_scenario_result *r = cs_test_solve(text, NULL, &s);
    assert_int_equal(cs_scenario_result_status(r), CS_OK);
    assert_true(cs_scenario_result_stable(r));
    const cs_scenario_rod *rod = cs_scenario_rod_at(s, 0);
    const cs_scenario_rod_result *v = cs_scenario_result_rod(r, 0);
    assert_true(rod->closed);
    assert_int_equal(rod->nv, 64);
    assert_int_equal(v->ne, 64);
    double EI = 2.1e11 * 1e-8 / 12, P = 0.2, R3 = 0.125;
    double along = v->points[0] - v->points[3 * 32] - 1.0, across = v->points[3 * 16 + 1] - v->points[3 * 48 + 1] - 1.0;
    double e_along = -(CS_PI / 4 - 2 / CS_PI) * P * R3 / EI, e_across = (2 / CS_PI - 0.5) * P * R3 / EI;
    printf("    diameter along the loads %.6e m (Roark %.6e), across %.6e m (Roark %.6e)\n", along, e_along, across,
           e_across);
    CS_CHECK_REL("ring: change of the diameter along the loads", fabs(along - e_along) / fabs(e_along), 2.5e-3);
    CS_CHECK_REL("ring: change of the diameter across the loads", fabs(across - e_across) / e_across, 1.5e-3);
    /* the pins on the symmetry axes carry nothing */
    double worst = 0;
    for (int64_t k = 0; k < v->nreactions; ++k)
        for (int c = 0; c < 3; ++c) worst = fmax(worst, fabs(v->reactions[k].value[c]));
    printf("    largest support reaction %.3e N\n", worst);
    assert_true(worst < 1e-7 * P); /* measured 1.2e-8 P: the solver tolerance */
    cs_scenario_result_destroy(&r);
    cs_scenario_destroy(&s);
}

/* Twisted straight rod: uniform torque GJ Φ / L_eff (the twist acts between the first and the
 * last edge's midpoints, 39 edge lengths apart) and shear stress √3 G τ r on a round section. */
static void scenario_twist_gives_uniform_torque(void **state)
{
    (void)state;
    const char *text =
        "{'format': 'cshell.scenario/1', 'materials': {'m': {'E': 4e10, 'nu': 0.3}},"
        " 'sections': {'round': {'type': 'ellipse', 'width': 0.006, 'height': 0.006}},"
        " 'rods': [{'name': 'rod', 'line': {'from': [0, 0, 0], 'to': [2, 0, 0], 'edges': 40},"
        "   'material': 'm', 'section': 'round', 'supports': [{'type': 'clamp', 'end': 'start'},"
        "   {'type': 'twist', 'end': 'end', 'angle_deg': 360}]}]}";
    cs_scenario *s = NULL;
    cs_scenario_result *r = cs_test_solve(text, NULL, &s);
    const cs_scenario_rod_result *v = cs_scenario_result_rod(r, 0);
    assert_int_equal(v->report.status, CS_OK);
    double GJ = cs_rod_edge(cs_scenario_rod_at(s, 0)->rod, 0)->GJ, Leff = 39 * 0.05;
    double torque = GJ * 2 * CS_PI / Leff, G = 4e10 / 2.6;
    const cs_scenario_reaction *last = &v->reactions[v->nreactions - 1];
    assert_true(last->is_torque && last->index == 39);
    CS_CHECK_REL("end torque vs GJ phi / L", fabs(last->value[0] - torque) / torque, 1e-12);
    double shear = sqrt(3) * G * (2 * CS_PI / Leff) * 0.003;
    CS_CHECK_REL("von Mises vs sqrt(3) G tau r", fabs(v->von_mises[20] - shear) / shear, 1e-3);
    cs_scenario_result_destroy(&r);
    cs_scenario_destroy(&s);
}

/* Convenience for reading back a result file. */
static json_t *cs_get(json_t *obj, const char *key)
{
    json_t *v = json_object_get(obj, key);
    if (!v) fail_msg("result lacks '%s'", key);
    return v;
}

static void cs_count_progress(void *ctx, const cs_scenario_rod_result *rod)
{
    assert_string_equal(rod->name, "beam");
    ++*(int *)ctx;
}

static void scenario_result_file_round_trip(void **state)
{
    (void)state;
    int calls = 0;
    cs_scenario_solve_def def = cs_scenario_solve_def_default();
    def.progress = cs_count_progress;
    def.progress_ctx = &calls;
    cs_scenario *s = NULL;
    cs_scenario_result *r =
        cs_test_solve(ROD(", 'd2': [0, 0, 1], 'supports': [{'type': 'clamp', 'end': 'start'}], "
                          "'loads': [{'type': 'force', 'vertex': 40, 'value': [0, 0.1, -0.5]}]"),
                      &def, &s);
    cs_error err;
    cs_error_clear(&err);
    char path[128];
    test_tmpdir_path("result.json", path, sizeof path);
    assert_int_equal(cs_scenario_result_write(r, path, &err), CS_OK);
    assert_int_equal(test_tmpdir_count(".tmp-"), 0);

    json_error_t je;
    json_t *root = json_load_file(path, 0, &je);
    if (!root) fail_msg("result does not parse: %s (line %d)", je.text, je.line);
    assert_string_equal(json_string_value(cs_get(root, "format")), "cshell.result/1");
    assert_string_equal(json_string_value(cs_get(root, "scenario")), "test");
    json_t *rod = json_array_get(cs_get(root, "rods"), 0);
    assert_non_null(rod);
    const cs_scenario_rod_result *v = cs_scenario_result_rod(r, 0);
    assert_string_equal(json_string_value(cs_get(rod, "name")), "beam");
    assert_string_equal(json_string_value(cs_get(rod, "status")), "ok");
    assert_int_equal(json_integer_value(cs_get(rod, "iterations")), v->report.iterations);
    assert_true(json_is_true(cs_get(rod, "stable")));
    assert_true(json_is_number(cs_get(rod, "gradient_norm")));
    json_t *energy = cs_get(rod, "energy");
    const char *terms[] = {"stretch", "bend", "twist", "external", "total"};
    for (int k = 0; k < 5; ++k) assert_true(json_is_number(cs_get(energy, terms[k])));
    /* 17 significant digits: doubles survive the round trip exactly */
    assert_true(json_real_value(cs_get(energy, "total")) == v->total_energy);
    json_t *points = cs_get(rod, "points");
    assert_int_equal(json_array_size(points), 41);
    assert_true(json_real_value(json_array_get(json_array_get(points, 40), 2)) == v->points[122]);
    assert_int_equal(json_array_size(cs_get(rod, "theta")), 40);
    json_t *frames = cs_get(rod, "frames");
    assert_int_equal(json_array_size(frames), 40);
    assert_int_equal(json_array_size(cs_get(json_array_get(frames, 7), "d2")), 3);
    assert_int_equal(json_array_size(cs_get(rod, "von_mises")), 41);
    assert_true(json_real_value(cs_get(rod, "max_von_mises")) == v->max_von_mises);
    json_t *reactions = cs_get(rod, "reactions");
    assert_int_equal(json_array_size(reactions), 3); /* vertices 0, 1 and edge 0 */
    assert_int_equal(json_integer_value(cs_get(json_array_get(reactions, 1), "vertex")), 1);
    assert_true(json_is_number(cs_get(json_array_get(reactions, 2), "torque")));
    json_decref(root);
    cs_scenario_result_destroy(&r);
    cs_scenario_destroy(&s);
    assert_int_equal(calls, 1);
}

/* ---------------------------------------------------------------------------------- */
/* Atomic output */

static void scenario_atomic_commit_and_abort(void **state)
{
    (void)state;
    char path[128];
    test_tmpdir_path("atomic.txt", path, sizeof path);
    cs_error err;
    cs_error_clear(&err);
    assert_int_equal(cs_write_file_atomic(path, "old\n", 4, &err), CS_OK);
    cs_atomic_file *f = cs_atomic_open(path, &err);
    assert_non_null(f);
    assert_int_equal(cs_atomic_printf(f, &err, "%s %d\n", "new", 2), CS_OK);
    assert_int_equal(test_tmpdir_count(".atomic.txt.tmp-"), 1);
    cs_atomic_abort(&f);
    assert_null(f);
    assert_int_equal(test_tmpdir_count(".tmp-"), 0);
    char *text = cs_read_file(path, NULL, &err);
    assert_string_equal(text, "old\n"); /* an aborted write leaves the old file */
    cs_free(text);
    assert_int_equal(chmod(path, 0640), 0); /* the replacement keeps the old file's mode */
    f = cs_atomic_open(path, &err);
    assert_int_equal(cs_atomic_printf(f, &err, "%s %d\n", "new", 2), CS_OK);
    assert_int_equal(cs_atomic_commit(&f, &err), CS_OK);
    assert_null(f);
    size_t n = 0;
    text = cs_read_file(path, &n, &err);
    assert_string_equal(text, "new 2\n");
    assert_int_equal(n, 6);
    cs_free(text);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0640);
    /* a new file gets 0666 less the umask, not the 0600 of mkstemp */
    char fresh[128];
    test_tmpdir_path("fresh.txt", fresh, sizeof fresh);
    mode_t old_mask = umask(022);
    assert_int_equal(cs_write_file_atomic(fresh, "x", 1, &err), CS_OK);
    umask(old_mask);
    assert_int_equal(stat(fresh, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0644);
}

static void scenario_atomic_failures_leave_nothing(void **state)
{
    (void)state;
    cs_error err;
    cs_error_clear(&err);
    assert_null(cs_atomic_open("/nonexistent/dir/out.json", &err));
    assert_int_equal(err.status, CS_ERR_IO);
    assert_non_null(strstr(err.message, "/nonexistent/dir/out.json"));
    /* a directory as target is refused before anything is written */
    char dir[192], inner[128];
    test_tmpdir_path("a_directory", dir, sizeof dir);
    assert_int_equal(mkdir(dir, 0755), 0);
    cs_error_clear(&err);
    assert_int_equal(cs_write_file_atomic(dir, "x", 1, &err), CS_ERR_IO);
    assert_non_null(strstr(err.message, "a_directory: is a directory"));
    /* a rename that fails at commit (the target became a non-empty directory meanwhile)
     * must remove the temporary file */
    test_tmpdir_path("late", inner, sizeof inner);
    cs_atomic_file *f = cs_atomic_open(inner, &err);
    assert_non_null(f);
    assert_int_equal(cs_atomic_write(f, "abc", 3, &err), CS_OK);
    assert_int_equal(mkdir(inner, 0755), 0);
    snprintf(dir, sizeof dir, "%s/child", inner);
    assert_int_equal(mkdir(dir, 0755), 0);
    assert_int_equal(cs_atomic_commit(&f, &err), CS_ERR_IO);
    assert_null(f);
    assert_non_null(strstr(err.message, "late: cannot replace the file"));
    assert_int_equal(test_tmpdir_count(".tmp-"), 0);
    rmdir(dir);
    rmdir(inner);
    test_tmpdir_path("a_directory", dir, sizeof dir);
    rmdir(dir);
}

/* ---------------------------------------------------------------------------------- */
/* Pictures */

static void scenario_picture_is_a_png(void **state)
{
    (void)state;
    const double pts[9] = {0, 0, 0, 1, 0, 0, 1, 1, 0.5}, vals[3] = {0, 1e6, 2e6};
    cs_render_polyline line = {3, pts, vals, {0, 0, 0}, 0, "line", 0};
    cs_render_marker mk = {CS_RENDER_MARKER_FORCE, {1, 1, 0.5}, {0, 0, -1}, NULL};
    cs_render_scene sc = {"title", NULL, 1, &line, 1, &mk, "value (MPa)", 1e6, 0, 0, false};
    char path[128];
    test_tmpdir_path("picture.png", path, sizeof path);
    cs_error err;
    cs_error_clear(&err);
    assert_int_equal(cs_render_polylines_png(path, &sc, NULL, &err), CS_OK);
    size_t n = 0;
    char *data = cs_read_file(path, &n, &err);
    assert_non_null(data);
    assert_true(n > 8 && memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0);
    cs_free(data);
    double bad[9] = {0, 0, 0, NAN, 0, 0, 1, 1, 1};
    line.points = bad;
    assert_int_equal(cs_render_polylines_png(path, &sc, NULL, &err), CS_ERR_INVALID);
    cs_render_def def = cs_render_def_default();
    def.width = 10;
    line.points = pts;
    assert_int_equal(cs_render_polylines_png(path, &sc, &def, &err), CS_ERR_INVALID);
    assert_int_equal(test_tmpdir_count(".tmp-"), 0);
}

/* n rods named r0, r1, ... except that rods[dup] is named like rods[0]. */
static char *rods_text(int n, int dup)
{
    size_t cap = (size_t)n * 200 + 1024, used = 0;
    char *t = malloc(cap);
    assert_non_null(t);
    used += (size_t)snprintf(t, cap,
                             "{\"format\": \"cshell.scenario/1\", \"materials\": {\"m\": {\"E\": 2e11, \"nu\": 0.3}},"
                             " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.01, \"height\": 0.002}},"
                             " \"rods\": [");
    for (int i = 0; i < n; ++i)
        used += (size_t)snprintf(t + used, cap - used,
                                 "%s{\"name\": \"r%d\", \"line\": {\"from\": [0, 0, 0], \"to\": [1, 0, 0], \"edges\": 8},"
                                 " \"material\": \"m\", \"section\": \"s\"}",
                                 i ? ", " : "", i == dup ? 0 : i);
    snprintf(t + used, cap - used, "]}");
    return t;
}

/* Allocation calls of a parse that must fail with a message containing want. */
static long failing_parse_calls(const char *text, const char *want)
{
    cs_error err;
    cs_error_clear(&err);
    test_alloc_install();
    test_alloc_fail_at(0);
    cs_scenario *s = cs_scenario_parse(text, "rods.json", &err);
    long calls = test_alloc_calls();
    test_alloc_uninstall();
    if (s || !strstr(err.message, want)) fail_msg("expected '%s', got '%s'", want, err.message);
    return calls;
}

/* Names are checked before any rod is built: a duplicate at the end of 2000 rods costs no more
 * allocations than one at rods[1] (building the rods first made 2000 rods' worth), and is
 * found in O(n log n), not by comparing each name with all before it. */
static void scenario_duplicate_names_are_found_before_building(void **state)
{
    (void)state;
    enum { N = 2000 };
    char *early = rods_text(N, 1), *late = rods_text(N, N - 1);
    long c_early = failing_parse_calls(early, "rods[1].name: 'r0' is already the name of rods[0]");
    double t0 = cs_clock_seconds();
    long c_late = failing_parse_calls(late, "rods[1999].name: 'r0' is already the name of rods[0]");
    double t = cs_clock_seconds() - t0;
    printf("    duplicate at rods[1]: %ld allocation calls; at rods[%d]: %ld (%.3f s)\n", c_early, N - 1, c_late, t);
    assert_true(labs(c_late - c_early) < 10); /* building one rod takes dozens */
    free(early);
    free(late);
}

int test_scenario_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(scenario_validation_errors_name_the_field),
        cmocka_unit_test(scenario_load_just_below_the_bound_solves),
        cmocka_unit_test(scenario_missing_file_is_an_io_error),
        cmocka_unit_test(scenario_valid_scenario_loads),
        cmocka_unit_test(scenario_cantilever_matches_beam_theory),
        cmocka_unit_test(scenario_closed_ring_matches_roark),
        cmocka_unit_test(scenario_twist_gives_uniform_torque),
        cmocka_unit_test(scenario_result_file_round_trip),
        cmocka_unit_test(scenario_atomic_commit_and_abort),
        cmocka_unit_test(scenario_atomic_failures_leave_nothing),
        cmocka_unit_test(scenario_picture_is_a_png),
        cmocka_unit_test(scenario_duplicate_names_are_found_before_building),
    };
    return cmocka_run_group_tests_name("scenario", tests, test_tmpdir_setup, test_tmpdir_teardown);
}
