/* Linkage files (cshell.linkage/1): the shipped examples load; format errors name their field
 * with the right status; a saved state reloads to the same energy (rel. 1e-12) and positions,
 * for straight and curved rest segments, also after a reload-deploy-save cycle; the OBJ +
 * ElasticRods cross-section input. */
#include "test_util.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/linkage.h"
#include "cshell/io.h"
#include "cshell/linkage_format.h"
#include "../fuzz/fuzz.h"

#define EX "examples/linkages/"
#define DATA "tests/data/elasticrods/"

/* ---- errors ---------------------------------------------------------------------------- */

/* A minimal valid file around the given joints, rods and extra top-level fields. */
static char *doc(const char *joints, const char *rods, const char *extra)
{
    static char buf[4096];
    snprintf(buf, sizeof buf,
             "{\"format\": \"cshell.linkage/1\", \"materials\": {\"m\": {\"E\": 1e9, \"nu\": 0.3}},"
             " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.01, \"height\": 0.002}},"
             " \"material\": \"m\", \"section\": \"s\", \"joints\": %s, \"rods\": %s%s}",
             joints, rods, extra);
    return buf;
}

/* Two rods crossing at one joint (an X), free ends. */
#define X_JOINTS "[[0, 0, 0]]"
#define X_RODS "[{\"joints\": [0], \"start\": [-1, -1, 0], \"end\": [1, 1, 0]}, " \
               "{\"joints\": [0], \"start\": [1, -1, 0], \"end\": [-1, 1, 0]}]"

static void linkage_format_minimal_loads(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *f = cs_linkage_file_parse(doc(X_JOINTS, X_RODS, ""), "t.json", &err);
    assert_non_null(f);
    const cs_linkage_def *d = cs_linkage_file_def(f);
    assert_int_equal(d->njoints, 1);
    assert_int_equal(d->nsegments, 4);
    assert_int_equal(d->pin_joint, 0);
    assert_true(d->average_angle);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    assert_non_null(lk);
    double a = cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)];
    assert_true(fabs(a - CS_PI / 2) < 1e-12);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
    assert_null(f);
}

/* Case k: text is refused with status st and one line "t.json: ..." containing what. */
static void expect_refused(size_t k, const char *text, const char *what, cs_status st)
{
    cs_error err;
    cs_error_clear(&err);
    cs_linkage_file *f = cs_linkage_file_parse(text, "t.json", &err);
    printf("    case %zu: %s\n", k, err.message);
    assert_null(f);
    assert_int_equal(err.status, st);
    assert_non_null(strstr(err.message, what));
    assert_non_null(strstr(err.message, "t.json: "));
    assert_null(strchr(err.message, '\n'));
}

static void linkage_format_errors_name_the_field(void **state)
{
    (void)state;
    char bad_json[] = "{\"format\": \"cshell.linkage/1\",";
    char c1[4096], c2[4096], c3[4096], c4[4096], c5[4096], c6[4096], c7[4096], c8[4096], c9[4096];
    snprintf(c1, sizeof c1, "%s", doc(X_JOINTS, X_RODS, ", \"colour\": 1"));
    /* missing joints: drop the field by renaming it to an unknown one is a different error, so
     * build the text by hand */
    snprintf(c2, sizeof c2,
             "{\"format\": \"cshell.linkage/1\", \"materials\": {\"m\": {\"E\": 1e9, \"nu\": 0.3}}, \"sections\": "
             "{\"s\": {\"type\": \"rectangle\", \"width\": 0.01, \"height\": 0.002}}, \"material\": \"m\", "
             "\"section\": \"s\", \"rods\": []}");
    /* a triangle of rods: every joint on two rods, but an odd cycle */
    snprintf(c3, sizeof c3, "%s",
             doc("[[0, 0, 0], [1, 0, 0], [0.5, 1, 0]]",
                 "[{\"joints\": [0, 1]}, {\"joints\": [1, 2]}, {\"joints\": [2, 0]}]", ""));
    /* three rods through joint 0 */
    snprintf(c4, sizeof c4, "%s",
             doc(X_JOINTS,
                 "[{\"joints\": [0], \"start\": [-1, -1, 0], \"end\": [1, 1, 0]}, "
                 "{\"joints\": [0], \"start\": [1, -1, 0], \"end\": [-1, 1, 0]}, "
                 "{\"joints\": [0], \"start\": [0, -1, 0], \"end\": [0, 1, 0]}]", ""));
    /* zero-length segment: the free start on the joint */
    snprintf(c5, sizeof c5, "%s",
             doc(X_JOINTS,
                 "[{\"joints\": [0], \"start\": [0, 0, 0], \"end\": [1, 1, 0]}, "
                 "{\"joints\": [0], \"start\": [1, -1, 0], \"end\": [-1, 1, 0]}]", ""));
    snprintf(c6, sizeof c6, "%s", doc(X_JOINTS, X_RODS, ", \"deployment\": {\"angle_deg\": 180}"));
    snprintf(c7, sizeof c7, "%s", doc(X_JOINTS, X_RODS, ", \"deployment\": {\"angle_deg\": -5}"));
    snprintf(c8, sizeof c8, "%s",
             doc(X_JOINTS,
                 "[{\"joints\": [0], \"start\": [-1, -1, 0], \"end\": [1, 1, 0], \"section\": \"t\"}, "
                 "{\"joints\": [3], \"start\": [1, -1, 0], \"end\": [-1, 1, 0]}]", ""));
    snprintf(c9, sizeof c9, "%s",
             doc(X_JOINTS,
                 "[{\"joints\": [0], \"start\": [-1, -1, 0], \"end\": [1, 1, 0], "
                 "\"segments\": [{\"points\": [[-1, -1, 0], [0, 0.1, 0]]}, {\"points\": [[0, 0, 0], [1, 1, 0]]}]}, "
                 "{\"joints\": [0], \"start\": [1, -1, 0], \"end\": [-1, 1, 0]}]", ""));
    const struct {
        const char *text, *what;
        cs_status st;
    } cases[] = {
        {bad_json, "t.json", CS_ERR_PARSE},
        {c1, "colour", CS_ERR_PARSE},
        {c2, "joints", CS_ERR_PARSE},
        {c3, "not bipartite", CS_ERR_INVALID},
        {c4, "rods[2].joints[0]: joint 0 is already on rods 0 and 1", CS_ERR_INVALID},
        {c5, "rods[0].start: zero-length segment", CS_ERR_INVALID},
        {c6, "deployment.angle_deg: 180 is outside (0, 180)", CS_ERR_INVALID},
        {c7, "deployment.angle_deg", CS_ERR_INVALID},
        {c8, "rods[0].section: unknown section 't'", CS_ERR_INVALID},
        {c9, "rods[0].segments[0].points", CS_ERR_INVALID},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) expect_refused(k, cases[k].text, cases[k].what, cases[k].st);
}

static void linkage_format_examples_load(void **state)
{
    (void)state;
    const char *names[] = {EX "fan_grid.json", EX "rhombic_grid.json", EX "curved_grid.json"};
    for (int k = 0; k < 3; ++k) {
        cs_error err;
        cs_linkage_file *f = cs_linkage_file_load(names[k], &err);
        if (!f) fail_msg("%s", err.message);
        cs_linkage *lk = cs_linkage_file_create(f, &err);
        assert_non_null(lk);
        assert_false(cs_linkage_file_has_state(f));
        cs_linkage_deployment dep = cs_linkage_file_deployment(f);
        assert_true(dep.angle > 0 && dep.angle < CS_PI);
        cs_linkage_destroy(&lk);
        cs_linkage_file_destroy(&f);
    }
}

/* ---- state round trip ------------------------------------------------------------------- */

/* Deploy lk (created from f) by delta in K steps, save, reload: same energy and positions. */
static void roundtrip(const cs_linkage_file *f, cs_linkage *lk, double delta, int K, cs_linkage_file **out,
                      cs_linkage **out_lk)
{
    cs_error err;
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_deploy_def def = cs_deploy_def_default();
    def.delta_angle = delta, def.steps = K, def.perturbation = 1e-3;
    cs_status st = cs_linkage_deploy(lk, q, &def, NULL, &err);
    if (st != CS_OK) fail_msg("deploy: %s", err.message);
    double E0 = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    char *text = cs_linkage_file_json(f, lk, NULL, &err);
    assert_non_null(text);
    cs_linkage_file *g = cs_linkage_file_parse(text, "saved.json", &err);
    cs_free(text);
    if (!g) fail_msg("%s", err.message);
    assert_true(cs_linkage_file_has_state(g));
    cs_linkage *lk2 = cs_linkage_file_create(g, &err);
    if (!lk2) fail_msg("%s", err.message);
    double E1 = cs_linkage_energy(lk2, cs_linkage_state(lk2), NULL);
    CS_CHECK_REL("energy after reload", fabs(E1 - E0) / fabs(E0), 1e-12);
    /* positions: every segment's rod state vertices */
    double num = 0, den = 0;
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        const double *x0 = cs_linkage_segment_state(lk, s), *x1 = cs_linkage_segment_state(lk2, s);
        for (int64_t i = 0; i < 3 * cs_rod_nvertices(rod); ++i) num += (x1[i] - x0[i]) * (x1[i] - x0[i]), den += x0[i] * x0[i];
    }
    CS_CHECK_REL("positions after reload", sqrt(num / den), 1e-13);
    /* the reloaded state is an equilibrium too: the gradient of the free variables is small */
    double *g0 = cs_malloc(sizeof(double) * (size_t)n), *g1 = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lk, cs_linkage_state(lk), g0, &err), CS_OK);
    assert_int_equal(cs_linkage_gradient(lk2, cs_linkage_state(lk2), g1, &err), CS_OK);
    const bool *fixed = cs_linkage_fixed(lk2);
    double n0 = 0, n1 = 0;
    for (int64_t i = 0; i < n; ++i)
        if (!fixed[i]) n0 += g0[i] * g0[i], n1 += g1[i] * g1[i];
    printf("    |g_free| saved %.3e, reloaded %.3e\n", sqrt(n0), sqrt(n1));
    assert_true(sqrt(n1) <= 1e-6 * (1 + fabs(E0)) + 10 * sqrt(n0));
    cs_free(g0), cs_free(g1), cs_free(q);
    *out = g, *out_lk = lk2;
}

static void linkage_format_state_roundtrip(void **state)
{
    (void)state;
    const char *names[] = {EX "fan_grid.json", EX "curved_grid.json"};
    for (int k = 0; k < 2; ++k) {
        cs_error err;
        cs_linkage_file *f = cs_linkage_file_load(names[k], &err);
        assert_non_null(f);
        cs_linkage *lk = cs_linkage_file_create(f, &err);
        assert_non_null(lk);
        cs_linkage_file *g = NULL, *h = NULL;
        cs_linkage *lk2 = NULL, *lk3 = NULL;
        printf("    %s\n", names[k]);
        roundtrip(f, lk, -0.5, 5, &g, &lk2);
        /* continue from the reloaded state, save again */
        roundtrip(g, lk2, -0.1, 2, &h, &lk3);
        cs_linkage_destroy(&lk), cs_linkage_destroy(&lk2), cs_linkage_destroy(&lk3);
        cs_linkage_file_destroy(&f), cs_linkage_file_destroy(&g), cs_linkage_file_destroy(&h);
    }
}

static void linkage_format_state_mismatch_is_an_error(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *f = cs_linkage_file_load(EX "fan_grid.json", &err);
    assert_non_null(f);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    char *text = cs_linkage_file_json(f, lk, NULL, &err);
    assert_non_null(text);
    /* a state of another size */
    char *p = strstr(text, "\"q\": [");
    assert_non_null(p);
    p += strlen("\"q\": [");
    while (*p == ' ' || *p == '\n') ++p;
    memcpy(p, "7, ", 3); /* prepend-ish: the first number becomes "7, " + its tail */
    cs_linkage_file *g = cs_linkage_file_parse(text, "saved.json", &err);
    printf("    %s\n", g ? "(loaded)" : err.message);
    if (g) {
        /* same size but different values: the energy check catches it */
        cs_linkage *lk2 = cs_linkage_file_create(g, &err);
        assert_null(lk2);
        printf("    %s\n", err.message);
        cs_linkage_file_destroy(&g);
    } else {
        assert_non_null(strstr(err.message, "state.q"));
    }
    cs_free(text);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
}

/* ---- OBJ input ------------------------------------------------------------------------- */

static void linkage_format_obj_input(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *f =
        cs_linkage_file_from_obj(DATA "nonuniform_linkage.obj", DATA "cross_sections/Rectangle.json", &err);
    if (!f) fail_msg("%s", err.message);
    const cs_linkage_def *d = cs_linkage_file_def(f);
    assert_int_equal(d->njoints, 97);
    assert_int_equal(d->nsegments, 170);
    assert_true(d->pin_joint >= 0 && d->pin_joint < 97);
    const cs_stress_material *m = cs_linkage_file_stress(f);
    assert_true(fabs(m[0].youngs - 2e10) < 1);
    assert_true(fabs(m[0].shear - 2e10 / 2.6) < 1);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    assert_non_null(lk);
    /* written back as cshell.linkage/1, it loads again with the same topology */
    char *text = cs_linkage_file_json(f, lk, NULL, &err);
    assert_non_null(text);
    cs_linkage_file *g = cs_linkage_file_parse(text, "obj.json", &err);
    if (!g) fail_msg("%s", err.message);
    assert_int_equal(cs_linkage_file_def(g)->nsegments, 170);
    cs_free(text);
    cs_linkage_file_destroy(&g);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
    assert_null(cs_linkage_file_from_obj(DATA "nonuniform_linkage.obj", DATA "missing.json", &err));
    assert_int_equal(err.status, CS_ERR_IO);
}

/* ---- cables ------------------------------------------------------------------------------ */

/* The X with cables of every kind (docs/formats.md "Cables"): the free end of rod A's arm toward
 * +x (segment 1, vertex 10) down to an anchor, and the joint to an anchor above; a deployment by
 * them. */
#define X_CABLES ", \"cables\": [{\"from\": {\"segment\": 1, \"vertex\": 10}, \"to\": {\"anchor\": [1, 1, -2]}, " \
                 "\"stiffness\": 500}, {\"from\": 0, \"to\": {\"anchor\": [0, 0, 3]}, \"stiffness\": 20, " \
                 "\"rest_length\": 2.5}], \"deployment\": {\"shortening\": 0.1}"

/* Cables are read, set on the built linkage, written with their current rest lengths and read
 * back to the same energy. */
static void linkage_format_cables(void **state)
{
    (void)state;
    cs_error err;
    cs_linkage_file *f = cs_linkage_file_parse(doc(X_JOINTS, X_RODS, X_CABLES), "t.json", &err);
    if (!f) fail_msg("%s", err.message);
    int64_t n;
    const cs_linkage_cable_def *c = cs_linkage_file_cables(f, &n);
    assert_int_equal(n, 2);
    assert_true(c[0].from.kind == CS_CABLE_VERTEX && c[0].from.segment == 1 && c[0].from.vertex == 10);
    assert_true(c[0].to.kind == CS_CABLE_ANCHOR && c[0].to.point[2] == -2 && isnan(c[0].rest_length));
    assert_true(c[1].from.kind == CS_CABLE_JOINT && c[1].stiffness == 20 && c[1].rest_length == 2.5);
    assert_true(cs_linkage_file_shortening(f) == 0.1);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    if (!lk) fail_msg("%s", err.message);
    assert_int_equal(cs_linkage_ncables(lk), 2);
    double span[2], L[2];
    cs_linkage_cable_spans(lk, cs_linkage_state(lk), span);
    cs_linkage_cable_rest_lengths(lk, L);
    assert_true(L[0] == span[0] && L[1] == 2.5); /* default: the flat span */
    assert_int_equal(cs_linkage_set_cable_shortening(lk, 0.2, &err), CS_OK);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    assert_true(cs_linkage_cable_energy(lk, cs_linkage_state(lk)) > 0 && e > 0);
    char *text = cs_linkage_file_json(f, lk, NULL, &err);
    assert_non_null(text);
    cs_linkage_file *g = cs_linkage_file_parse(text, "written.json", &err);
    if (!g) fail_msg("%s", err.message);
    cs_linkage *lg = cs_linkage_file_create(g, &err);
    if (!lg) fail_msg("%s", err.message);
    double Lg[2];
    cs_linkage_cable_rest_lengths(lg, Lg);
    double eg = cs_linkage_energy(lg, cs_linkage_state(lg), NULL);
    printf("    rest lengths %.12g %.12g m after 20%% shortening, reread %.12g %.12g m; energy %.12e, reread %.12e J\n",
           L[0] * 0.8, L[1] * 0.8, Lg[0], Lg[1], e, eg);
    assert_true(fabs(Lg[0] - 0.8 * L[0]) <= 1e-15 * L[0] && fabs(Lg[1] - 0.8 * L[1]) <= 1e-15 * L[1]);
    CS_CHECK_REL("reread cables: energy", fabs(eg - e) / e, 1e-14);
    assert_true(cs_linkage_file_shortening(g) == 0.1);
    cs_free(text);
    cs_linkage_destroy(&lg), cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&g), cs_linkage_file_destroy(&f);
}

/* Bad cables: one line naming the field, the right status. */
static void linkage_format_cables_errors(void **state)
{
    (void)state;
    const struct {
        const char *extra, *what;
        cs_status st;
    } cases[] = {
        {", \"cables\": [{\"to\": 0, \"stiffness\": 1}]", "cables[0].from: required field is missing", CS_ERR_PARSE},
        {", \"cables\": [{\"from\": \"a\", \"to\": 0, \"stiffness\": 1}]", "cables[0].from: expected a joint index",
         CS_ERR_PARSE},
        {", \"cables\": [{\"from\": 0, \"to\": {\"anchor\": [0, 0, 1]}, \"stifness\": 1}]", "stifness", CS_ERR_PARSE},
        {", \"cables\": [{\"from\": 0, \"to\": {\"anchor\": [0, 0, 1]}, \"stiffness\": 0}]", "cables[0].stiffness",
         CS_ERR_INVALID},
        {", \"cables\": [{\"from\": 0, \"to\": {\"anchor\": [0, 0, 1]}, \"stiffness\": 1, \"rest_length\": 0}]",
         "cables[0].rest_length", CS_ERR_INVALID},
        {", \"cables\": [{\"from\": {\"anchor\": [0, 0, 1]}, \"to\": {\"anchor\": [0, 1, 1]}, \"stiffness\": 1}]",
         "cables[0]: both ends are anchors", CS_ERR_INVALID},
        {", \"cables\": [{\"from\": {\"segment\": 1, \"vertex\": -1}, \"to\": 0, \"stiffness\": 1}]",
         "cables[0].from.vertex: -1 is not an index", CS_ERR_INVALID},
        {", \"cables\": [{\"from\": {\"segment\": 9, \"vertex\": 3}, \"to\": 0, \"stiffness\": 1}]",
         "cables: cable 0: from: segment 9 out of range", CS_ERR_INVALID},
        {", \"cables\": [{\"from\": {\"segment\": 1, \"vertex\": 0}, \"to\": 0, \"stiffness\": 1}]",
         "cables: cable 0: from: vertex 0 of segment 1 is on a joint edge", CS_ERR_INVALID},
        {", \"cables\": [{\"from\": 0, \"to\": 3, \"stiffness\": 1}]", "cables: cable 0: to: joint 3 out of range",
         CS_ERR_INVALID},
        {", \"cables\": [{\"from\": 0, \"to\": {\"anchor\": [0, 0, 0]}, \"stiffness\": 1}]",
         "cables: cable 0: rest_length must be finite and > 0", CS_ERR_INVALID},
        {", \"deployment\": {\"shortening\": 0.1}", "deployment.shortening: a deployment by cables needs 'cables'",
         CS_ERR_INVALID},
        {", \"cables\": [{\"from\": 0, \"to\": {\"anchor\": [0, 0, 1]}, \"stiffness\": 1}], "
         "\"deployment\": {\"shortening\": 0.1, \"angle_deg\": 40}",
         "deployment: give at most one of an angle and 'shortening'", CS_ERR_PARSE},
    };
    char text[4096];
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        snprintf(text, sizeof text, "%s", doc(X_JOINTS, X_RODS, cases[k].extra));
        expect_refused(k, text, cases[k].what, cases[k].st);
    }
}

/* The fuzz harness of the linkage reader accepts its cables seed (parse, build, write, reread). */
static void linkage_format_cables_fuzz_seed(void **state)
{
    (void)state;
    cs_error err;
    size_t n = 0;
    char *text = cs_read_file("fuzz/corpus/linkage/cables_x.json", &n, &err);
    if (!text) fail_msg("%s", err.message);
    assert_int_equal(csi_fuzz_linkage((const uint8_t *)text, n), 0);
    cs_linkage_file *f = cs_linkage_file_parse(text, "cables_x.json", &err);
    if (!f) fail_msg("%s", err.message);
    int64_t nc;
    cs_linkage_file_cables(f, &nc);
    assert_int_equal(nc, 3);
    cs_linkage_file_destroy(&f);
    cs_free(text);
}

/* Closed rods: "closed": true closes a rod from its last joint back to its first (one segment per
 * joint); the seed of two closed rings with spokes reads (the fuzz harness too), builds with the
 * closing segments chained, deploys, writes "closed" back and reloads to the same state; a closed
 * rod with a free end, with one joint, or with the wrong number of rest shapes is refused; an OBJ
 * ring becomes a closed rod that is written and read back. */
static void linkage_format_closed_rods(void **state)
{
    (void)state;
    cs_error err;
    size_t n = 0;
    char *text = cs_read_file("fuzz/corpus/linkage/closed_rings.json", &n, &err);
    if (!text) fail_msg("%s", err.message);
    assert_int_equal(csi_fuzz_linkage((const uint8_t *)text, n), 0);
    cs_linkage_file *f = cs_linkage_file_parse(text, "closed_rings.json", &err);
    cs_free(text);
    if (!f) fail_msg("%s", err.message);
    const cs_linkage_def *d = cs_linkage_file_def(f);
    assert_int_equal(d->nsegments, 2 * 6 + 6 * 3);
    assert_int_equal(d->segments[5].joint_end, d->segments[0].joint_start);
    assert_int_equal(d->segments[11].joint_end, d->segments[6].joint_start);
    cs_linkage *lk = cs_linkage_file_create(f, &err);
    if (!lk) fail_msg("%s", err.message);
    assert_int_equal(cs_linkage_nrods(lk), 8);
    double e0 = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    printf("    closed rings at rest: energy %.3e J (tol 1e-12)\n", e0);
    assert_true(e0 <= 1e-12);
    char *written = cs_linkage_file_json(f, lk, NULL, &err);
    assert_non_null(written);
    assert_non_null(strstr(written, "\"closed\": true"));
    cs_free(written);
    cs_linkage_file *g = NULL;
    cs_linkage *lk2 = NULL;
    roundtrip(f, lk, -0.05, 2, &g, &lk2);
    cs_linkage_destroy(&lk), cs_linkage_destroy(&lk2);
    cs_linkage_file_destroy(&f), cs_linkage_file_destroy(&g);

    const char *sq = "[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]";
    char c[4][4096];
    snprintf(c[0], sizeof c[0], "%s",
             doc(sq, "[{\"joints\": [0, 1, 2, 3], \"closed\": true, \"start\": [0, -1, 0]}]", ""));
    snprintf(c[1], sizeof c[1], "%s", doc(sq, "[{\"joints\": [0], \"closed\": true}]", ""));
    snprintf(c[2], sizeof c[2], "%s",
             doc(sq, "[{\"joints\": [0, 1, 2, 3], \"closed\": true, \"segments\": [{\"points\": [[0, 0, 0], [1, 0, 0]]}]}]", ""));
    snprintf(c[3], sizeof c[3], "%s", doc(sq, "[{\"joints\": [0, 1, 2, 3], \"closed\": 1}]", ""));
    const struct {
        const char *text, *what;
        cs_status st;
    } cases[] = {
        {c[0], "rods[0].start: a closed rod has no free end", CS_ERR_INVALID},
        {c[1], "rods[0].joints: a closed rod must pass through at least two joints", CS_ERR_INVALID},
        {c[2], "the closing one from its last joint to its first", CS_ERR_INVALID},
        {c[3], "rods[0].closed", CS_ERR_PARSE},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) expect_refused(k, cases[k].text, cases[k].what, cases[k].st);

    /* an OBJ line graph whose ring returns to its first vertex: a closed rod, written with "closed" */
    cs_linkage_file *o = cs_linkage_file_from_obj(DATA "closed_ring.obj", DATA "cross_sections/Rectangle.json", &err);
    if (!o) fail_msg("%s", err.message);
    const cs_linkage_def *od = cs_linkage_file_def(o);
    assert_int_equal(od->njoints, 8);
    assert_int_equal(od->nsegments, 8 + 8 * 2);
    assert_int_equal(od->segments[7].joint_end, od->segments[0].joint_start);
    cs_linkage *olk = cs_linkage_file_create(o, &err);
    if (!olk) fail_msg("%s", err.message);
    char *otext = cs_linkage_file_json(o, olk, NULL, &err);
    assert_non_null(otext);
    assert_non_null(strstr(otext, "\"closed\": true"));
    cs_linkage_file *o2 = cs_linkage_file_parse(otext, "ring.json", &err);
    cs_free(otext);
    if (!o2) fail_msg("%s", err.message);
    assert_int_equal(cs_linkage_file_def(o2)->nsegments, 24);
    cs_linkage_file_destroy(&o2);
    cs_linkage_destroy(&olk);
    cs_linkage_file_destroy(&o);
}

int test_linkage_format_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(linkage_format_minimal_loads),
        cmocka_unit_test(linkage_format_errors_name_the_field),
        cmocka_unit_test(linkage_format_examples_load),
        cmocka_unit_test(linkage_format_state_roundtrip),
        cmocka_unit_test(linkage_format_state_mismatch_is_an_error),
        cmocka_unit_test(linkage_format_obj_input),
        cmocka_unit_test(linkage_format_cables),
        cmocka_unit_test(linkage_format_cables_errors),
        cmocka_unit_test(linkage_format_cables_fuzz_seed),
        cmocka_unit_test(linkage_format_closed_rods),
    };
    return cmocka_run_group_tests_name("linkage_format", tests, NULL, NULL);
}
