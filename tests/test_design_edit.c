/* The edit language and the family options as text (cshell/design_edit.h,
 * cshell/design_family_def.h): every edit kind parsed, every error path with its message and
 * nothing left allocated, parse -> format -> parse giving the same edit, the polar edits, the
 * family options and their rules, and layouts built through the library equal to the designs
 * that `cshell generate` wrote (examples/designs, tests/data/design_edit). */
#include "test_util.h"
#include "test_alloc.h"

#include <stdlib.h>
#include <string.h>

#include "cshell/design_edit.h"
#include "cshell/design_family_def.h"
#include "cshell/design_format.h"

/* ---------------------------------------------------------------------------------- */
/* Helpers */

static bool same_number(double a, double b) { return (isnan(a) && isnan(b)) || a == b; }

static bool same_doubles(const double *a, const double *b, int64_t n)
{
    for (int64_t i = 0; i < n; ++i)
        if (!same_number(a[i], b[i])) return false;
    return true;
}

static bool same_indices(const int64_t *a, const int64_t *b, int64_t n) { return n == 0 || !memcmp(a, b, sizeof *a * (size_t)n); }

/* Field-wise equality of two edits (NaN equal to NaN: an unset optional key). */
static bool same_edit(const cs_edit *a, const cs_edit *b)
{
    if (a->kind != b->kind) return false;
    switch (a->kind) {
    case CS_EDIT_MOBIUS: return same_doubles(&a->mobius.height, &b->mobius.height, 6);
    case CS_EDIT_HARMONIC:
        return a->harmonic.npoly == b->harmonic.npoly && a->harmonic.weights == b->harmonic.weights &&
               same_doubles(a->harmonic.poly, b->harmonic.poly, 2 * a->harmonic.npoly);
    case CS_EDIT_BFF:
        return a->bff.mode == b->bff.mode && a->bff.ncorners == b->bff.ncorners && a->bff.nangles == b->bff.nangles &&
               same_indices(a->bff.corners, b->bff.corners, a->bff.ncorners) &&
               same_doubles(a->bff.angles, b->bff.angles, a->bff.nangles) && same_number(a->bff.scale, b->bff.scale) &&
               same_doubles(a->bff.gradient, b->bff.gradient, 2);
    case CS_EDIT_RBF:
        return same_doubles(a->rbf.centre, b->rbf.centre, 2) && same_number(a->rbf.strength, b->rbf.strength) &&
               same_number(a->rbf.extent, b->rbf.extent);
    case CS_EDIT_DROP_LONG: return same_number(a->drop_length, b->drop_length);
    case CS_EDIT_REMOVE_NODES:
        return a->remove.nnodes == b->remove.nnodes && same_indices(a->remove.nodes, b->remove.nodes, a->remove.nnodes);
    }
    return false;
}

static cs_edit parse_ok(const char *spec)
{
    cs_edit e;
    cs_error err;
    cs_error_clear(&err);
    if (cs_edit_parse(spec, &e, &err) != CS_OK) fail_msg("'%s': %s", spec, err.message);
    return e;
}

/* ---------------------------------------------------------------------------------- */
/* Parsing every kind */

static void design_edit_parse_kinds(void **state)
{
    (void)state;
    cs_edit e = parse_ok("mobius:height=0.1,rx=30,ry=-15,radius=0.4,cx=0.1,cy=-0.2");
    assert_int_equal(e.kind, CS_EDIT_MOBIUS);
    const double m[6] = {0.1, 30, -15, 0.4, 0.1, -0.2};
    assert_true(same_doubles(&e.mobius.height, m, 6));
    cs_edit_free(&e);
    e = parse_ok("mobius");
    assert_true(e.mobius.height == 0 && e.mobius.rx == 0 && e.mobius.ry == 0);
    assert_true(isnan(e.mobius.radius) && isnan(e.mobius.cx) && isnan(e.mobius.cy));

    e = parse_ok("harmonic:polygon=0,0;1,0;1.5,1;-0.5,1,weights=meanvalue");
    const double poly[8] = {0, 0, 1, 0, 1.5, 1, -0.5, 1};
    assert_int_equal(e.harmonic.npoly, 4);
    assert_true(same_doubles(e.harmonic.poly, poly, 8));
    assert_int_equal(e.harmonic.weights, CS_HARMONIC_MEAN_VALUE);
    cs_edit_free(&e);
    e = parse_ok("harmonic:weights=cotan,polygon=0,0;1,0;0,1");
    assert_int_equal(e.harmonic.npoly, 3);
    assert_int_equal(e.harmonic.weights, CS_HARMONIC_COTAN);
    cs_edit_free(&e);

    e = parse_ok("bff");
    assert_int_equal(e.bff.mode, CS_EDIT_BFF_DISK);
    e = parse_ok("bff:shape=disk");
    assert_int_equal(e.bff.mode, CS_EDIT_BFF_DISK);
    e = parse_ok("bff:corners=0,3,6,9,angles=80,100,80.5,99.5");
    const int64_t corners[4] = {0, 3, 6, 9};
    const double angles[4] = {80, 100, 80.5, 99.5};
    assert_int_equal(e.bff.mode, CS_EDIT_BFF_CORNERS);
    assert_int_equal(e.bff.ncorners, 4);
    assert_int_equal(e.bff.nangles, 4);
    assert_true(same_indices(e.bff.corners, corners, 4) && same_doubles(e.bff.angles, angles, 4));
    cs_edit_free(&e);
    e = parse_ok("bff:scale=0.1,gradient=1,-2");
    assert_int_equal(e.bff.mode, CS_EDIT_BFF_SCALE);
    assert_true(e.bff.scale == 0.1 && e.bff.gradient[0] == 1 && e.bff.gradient[1] == -2);
    cs_edit_free(&e);

    e = parse_ok("rbf:strength=-0.03,extent=0.1,x=0.05,y=1e-2");
    assert_true(e.rbf.strength == -0.03 && e.rbf.extent == 0.1 && e.rbf.centre[0] == 0.05 && e.rbf.centre[1] == 0.01);
    e = parse_ok("rbf:extent=2,strength=1");
    assert_true(e.rbf.strength == 1 && e.rbf.extent == 2 && e.rbf.centre[0] == 0 && e.rbf.centre[1] == 0);
    e = parse_ok("drop-long:length=0.12");
    assert_true(e.kind == CS_EDIT_DROP_LONG && e.drop_length == 0.12);
    e = parse_ok("remove:nodes=0,5,30");
    const int64_t nodes[3] = {0, 5, 30};
    assert_int_equal(e.remove.nnodes, 3);
    assert_true(same_indices(e.remove.nodes, nodes, 3));
    cs_edit_free(&e);
    assert_null(e.remove.nodes);
    assert_string_equal(cs_edit_kind_name(CS_EDIT_DROP_LONG), "drop-long");
}

/* ---------------------------------------------------------------------------------- */
/* Error paths: the message, and nothing left allocated */

static const struct {
    const char *spec, *message;
} parse_errors[] = {
    /* unknown kind, syntax */
    {"twist:a=1", "unknown edit 'twist' (edits: mobius, harmonic, bff, rbf, drop-long, remove)"},
    {"", "unknown edit '' (edits: mobius, harmonic, bff, rbf, drop-long, remove)"},
    {"mobius:", "nothing after ':' (keys: height, rx, ry, radius, cx, cy)"},
    {"mobius:height", "'height' is not key=value (keys: height, rx, ry, radius, cx, cy)"},
    {"rbf:strength=1,,extent=1", "key 'strength': '1,' is not a number"},
    {"rbf:strength=1,extent=", "key 'extent' has no value"},
    /* unknown key, repeated key */
    {"mobius:hieght=1", "unknown key 'hieght' for mobius (keys: height, rx, ry, radius, cx, cy)"},
    {"rbf:=1", "unknown key '' for rbf (keys: strength, extent, x, y)"},
    {"mobius:rx=1,rx=2", "key 'rx' given twice"},
    {"drop-long:length=0.2,length=0.3", "key 'length' given twice"},
    /* bad numbers: the whole piece must be the number */
    {"rbf:strength=lots,extent=1", "key 'strength': 'lots' is not a number"},
    {"rbf:strength=1x,extent=1", "key 'strength': '1x' is not a number"},
    {"rbf:strength=1e999,extent=1", "key 'strength': '1e999' is not a number"},
    {"rbf:strength=nan,extent=1", "key 'strength': 'nan' is not a number"},
    {"mobius:height=1,2", "key 'height': '1,2' is not a number"},
    {"remove:nodes=1,x", "key 'nodes': 'x' is not a node index (an integer >= 0)"},
    {"remove:nodes=1.5", "key 'nodes': '1.5' is not a node index (an integer >= 0)"},
    {"remove:nodes=1,-2", "key 'nodes': '-2' is not a node index (an integer >= 0)"},
    {"bff:corners=0,5,35,angles=100,x,160", "key 'angles': '100,x,160' is not a list of numbers (degrees)"},
    {"bff:scale=1,gradient=1", "key 'gradient': '1' is not GX,GY"},
    {"harmonic:polygon=0,0;1;1,1", "key 'polygon': vertex 1 '1' is not X,Y"},
    /* out of range */
    {"drop-long:length=-1", "key 'length': -1 must be > 0"},
    {"rbf:strength=1,extent=0", "key 'extent': 0 must be > 0"},
    {"mobius:radius=-1", "key 'radius': -1 must be > 0"},
    {"harmonic:polygon=0,0;0,1;1,1", "key 'polygon': the polygon must be counter-clockwise (positive area)"},
    {"harmonic:polygon=0,0;1,0", "key 'polygon': needs at least 3 vertices, got 2"},
    {"harmonic:polygon=0,0;1,0;1,1,weights=uniform", "key 'weights': 'uniform' is neither 'cotan' nor 'meanvalue'"},
    {"bff:shape=square", "key 'shape': 'square' is not 'disk'"},
    {"bff:corners=0,5", "key 'corners': needs at least 3 corners"},
    {"bff:corners=0,5,35,angles=100,100,100", "key 'angles': the turning angles sum to 300, not 360"},
    {"bff:corners=0,5,35,angles=100,100", "key 'angles': 2 angles for 3 corners"},
    {"bff:corners=0,5,5", "key 'corners': node 5 is listed twice"},
    /* missing required keys, combinations */
    {"rbf:strength=1", "missing key 'extent'"},
    {"rbf:extent=1", "missing key 'strength'"},
    {"rbf", "missing key 'strength'"},
    {"harmonic:weights=cotan", "missing key 'polygon'"},
    {"drop-long", "missing key 'length'"},
    {"remove", "missing key 'nodes'"},
    {"bff:scale=0,corners=0,5,35", "give one of 'shape', 'corners' and 'scale'"},
    {"bff:shape=disk,scale=1", "give one of 'shape', 'corners' and 'scale'"},
    {"bff:angles=90,90,90,90", "key 'angles' needs 'corners'"},
    {"bff:gradient=1,1", "key 'gradient' needs 'scale'"},
};

static void design_edit_parse_errors(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof parse_errors / sizeof parse_errors[0]; ++i) {
        cs_alloc_stats s0 = cs_alloc_stats_get();
        cs_edit e;
        cs_error err;
        cs_error_clear(&err);
        cs_status st = cs_edit_parse(parse_errors[i].spec, &e, &err);
        if (st != CS_ERR_INVALID) fail_msg("'%s': status %d, expected invalid", parse_errors[i].spec, (int)st);
        if (strcmp(err.message, parse_errors[i].message) != 0)
            fail_msg("'%s': message '%s', expected '%s'", parse_errors[i].spec, err.message, parse_errors[i].message);
        assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
    }
    printf("    %zu malformed edits refused with their messages, nothing left allocated\n",
           sizeof parse_errors / sizeof parse_errors[0]);
}

/* Every allocation of a parse failing in turn: CS_ERR_NOMEM and nothing left allocated. */
static void design_edit_parse_nomem(void **state)
{
    (void)state;
    const char *spec = "harmonic:polygon=0,0;1,0;1,1;0,1,weights=meanvalue";
    cs_error err;
    cs_edit e;
    test_alloc_install();
    cs_alloc_stats s0 = cs_alloc_stats_get();
    assert_int_equal(cs_edit_parse(spec, &e, &err), CS_OK);
    long n = test_alloc_calls();
    cs_edit_free(&e);
    assert_true(n >= 2);
    for (long k = 1; k <= n; ++k) {
        test_alloc_fail_at(k);
        assert_int_equal(cs_edit_parse(spec, &e, &err), CS_ERR_NOMEM);
        assert_true(test_alloc_failed());
        assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
    }
    test_alloc_uninstall();
    printf("    cs_edit_parse: %ld allocations, each failing in turn gives CS_ERR_NOMEM\n", n);
}

/* ---------------------------------------------------------------------------------- */
/* Round trip */

static const char *const round_trip_specs[][2] = {
    {"mobius", "mobius"},
    {"mobius:height=0.1,rx=30,ry=15", "mobius:height=0.1,rx=30,ry=15"},
    {"mobius:cy=0,radius=0.4,height=0.05,rx=10,ry=0,cx=0.1", "mobius:height=0.05,rx=10,radius=0.4,cx=0.1,cy=0"},
    {"harmonic:polygon=-0.25,-0.25;0.25,-0.25;0.15,0.24;0,0.44;-0.15,0.24,weights=cotan",
     "harmonic:polygon=-0.25,-0.25;0.25,-0.25;0.15,0.24;0,0.44;-0.15,0.24"},
    {"harmonic:weights=meanvalue,polygon=0,0;1,0;0,1", "harmonic:polygon=0,0;1,0;0,1,weights=meanvalue"},
    {"bff:shape=disk", "bff"},
    {"bff:corners=0,3,6,48,45,42", "bff:corners=0,3,6,48,45,42"},
    {"bff:angles=60,120,60,120,corners=0,6,48,42", "bff:corners=0,6,48,42,angles=60,120,60,120"},
    {"bff:scale=0.1,gradient=1,0", "bff:scale=0.1,gradient=1,0"},
    {"bff:scale=-0", "bff:scale=-0"},
    {"rbf:strength=0.05,extent=0.12", "rbf:strength=0.05,extent=0.12"},
    {"rbf:y=-1e-300,x=3.0000000000000004,extent=1e5,strength=-2.5e-7", "rbf:strength=-2.5e-07,extent=100000,x=3.0000000000000004,y=-1e-300"},
    {"drop-long:length=0.075", "drop-long:length=0.075"},
    {"remove:nodes=0,7", "remove:nodes=0,7"},
};

static void round_trip(const cs_edit *a, const char *label)
{
    cs_error err;
    char *text = cs_edit_format(a, &err);
    if (!text) fail_msg("%s: format: %s", label, err.message);
    cs_edit b = parse_ok(text);
    if (!same_edit(a, &b)) fail_msg("%s: '%s' reads back as another edit", label, text);
    char *again = cs_edit_format(&b, &err);
    assert_non_null(again);
    assert_string_equal(again, text);
    cs_free(again), cs_free(text);
    cs_edit_free(&b);
}

static void design_edit_round_trip(void **state)
{
    (void)state;
    cs_error err;
    for (size_t i = 0; i < sizeof round_trip_specs / sizeof round_trip_specs[0]; ++i) {
        cs_edit a = parse_ok(round_trip_specs[i][0]);
        char *text = cs_edit_format(&a, &err);
        assert_non_null(text);
        if (strcmp(text, round_trip_specs[i][1]) != 0)
            fail_msg("'%s' formats as '%s', expected '%s'", round_trip_specs[i][0], text, round_trip_specs[i][1]);
        cs_free(text);
        round_trip(&a, round_trip_specs[i][0]);
        cs_edit_free(&a);
    }
    /* edits built in code, with numbers that need all 17 digits */
    cs_test_rng rng = {12345};
    for (int t = 0; t < 200; ++t) {
        cs_edit a = cs_edit_def_default((cs_edit_kind)(t % 6));
        switch (a.kind) {
        case CS_EDIT_MOBIUS:
            a.mobius.height = cs_test_uniform(&rng, -1, 1), a.mobius.rx = cs_test_uniform(&rng, -90, 90);
            if (t % 12 == 0) a.mobius.radius = cs_test_uniform(&rng, 0.1, 2), a.mobius.cy = cs_test_uniform(&rng, -1, 1);
            break;
        case CS_EDIT_HARMONIC:
            a.harmonic.npoly = 3, a.harmonic.poly = cs_malloc(6 * sizeof(double));
            for (int i = 0; i < 3; ++i) {
                double r = cs_test_uniform(&rng, 0.5, 1.5), th = 2 * CS_PI * i / 3 + cs_test_uniform(&rng, -0.3, 0.3);
                a.harmonic.poly[2 * i] = r * cos(th), a.harmonic.poly[2 * i + 1] = r * sin(th);
            }
            break;
        case CS_EDIT_BFF:
            a.bff.mode = CS_EDIT_BFF_SCALE, a.bff.scale = cs_test_uniform(&rng, -1, 1);
            a.bff.gradient[1] = cs_test_uniform(&rng, -1, 1);
            break;
        case CS_EDIT_RBF:
            a.rbf.strength = cs_test_uniform(&rng, -1, 1), a.rbf.extent = cs_test_uniform(&rng, 1e-3, 1);
            a.rbf.centre[0] = cs_test_uniform(&rng, -1e3, 1e3);
            break;
        case CS_EDIT_DROP_LONG: a.drop_length = cs_test_uniform(&rng, 1e-6, 1e6); break;
        case CS_EDIT_REMOVE_NODES:
            a.remove.nnodes = 2, a.remove.nodes = cs_malloc(2 * sizeof(int64_t));
            a.remove.nodes[0] = t, a.remove.nodes[1] = (int64_t)1 << 40;
            break;
        }
        round_trip(&a, "random edit");
        cs_edit_free(&a);
    }
    printf("    %zu specs and 200 random edits: parse -> format -> parse gives the same edit\n",
           sizeof round_trip_specs / sizeof round_trip_specs[0]);
}

/* Edits built in code are checked like parsed ones (format and apply refuse them). */
static void design_edit_check(void **state)
{
    (void)state;
    cs_error err;
    cs_edit e = cs_edit_def_default(CS_EDIT_RBF);
    e.rbf.strength = 0.1;
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "missing key 'extent'");
    assert_null(cs_edit_format(&e, &err));
    e.rbf.extent = -1;
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "key 'extent': -1 must be > 0");
    e.rbf.extent = 0.5, e.rbf.centre[0] = INFINITY;
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
    e.rbf.centre[0] = 0;
    assert_int_equal(cs_edit_check(&e, &err), CS_OK);

    e = cs_edit_def_default(CS_EDIT_BFF);
    e.bff.mode = CS_EDIT_BFF_CORNERS;
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "key 'corners': needs at least 3 corners");
    e = cs_edit_def_default(CS_EDIT_HARMONIC);
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "key 'polygon': needs at least 3 vertices, got 0");
    e = cs_edit_def_default(CS_EDIT_DROP_LONG);
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "missing key 'length'");
    e.kind = (cs_edit_kind)17;
    assert_int_equal(cs_edit_check(&e, &err), CS_ERR_INVALID);
}

/* ---------------------------------------------------------------------------------- */
/* Polar-rectangle edits */

static void design_edit_polar(void **state)
{
    (void)state;
    cs_polar_edit p;
    cs_error err;
    assert_int_equal(cs_polar_edit_parse("rbf:strength=0.1,extent=0.3,theta=180,rho=0.5", &p, &err), CS_OK);
    assert_int_equal(p.kind, CS_POLAR_RBF);
    assert_true(p.strength == 0.1 && p.extent == 0.3 && p.theta == 180 * CS_PI / 180 && p.rho == 0.5);
    assert_int_equal(cs_polar_edit_parse("profile:power=1.5", &p, &err), CS_OK);
    assert_true(p.kind == CS_POLAR_PROFILE && p.power == 1.5);
    assert_int_equal(cs_polar_edit_parse("twist:angle=30", &p, &err), CS_OK);
    assert_true(p.kind == CS_POLAR_TWIST && p.tau == 30 * CS_PI / 180);
    assert_int_equal(cs_polar_edit_parse("profile:power=2,", &p, &err), CS_OK); /* a trailing comma ends nothing */
    static const char *const bad[][2] = {
        {"swirl:a=1", "unknown edit 'swirl' (edits: rbf, profile, twist)"},
        {"profile:pow=1", "unknown key 'pow' for profile (keys: power)"},
        {"profile:power", "'power' is not key=value (keys: power)"},
        {"profile:power=1,,", "'' is not key=value (keys: power)"},
        {"twist:angle=10,angle=20", "key 'angle' given twice"},
        {"profile:power=x", "key 'power': 'x' is not a number"},
        {"rbf:strength=1,extent=1,rho=1,2", "'2' is not key=value (keys: strength, extent, theta, rho)"},
        {"rbf:strength=1", "missing key 'extent'"},
        {"profile", "missing key 'power'"},
        {"profile:power=0", "key 'power' must be > 0"},
        {"rbf:strength=1,extent=-1", "key 'extent' must be > 0"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        cs_error_clear(&err);
        if (cs_polar_edit_parse(bad[i][0], &p, &err) != CS_ERR_INVALID || strcmp(err.message, bad[i][1]) != 0)
            fail_msg("'%s': '%s', expected '%s'", bad[i][0], err.message, bad[i][1]);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Family options */

static cs_status set(cs_family_def *d, const char *name, const char *value, cs_error *err)
{
    cs_error_clear(err);
    return cs_family_def_set(d, name, value, err);
}

static void design_edit_family_options(void **state)
{
    (void)state;
    cs_error err;
    cs_family_kind kind;
    assert_int_equal(cs_family_kind_parse("annulus", &kind, &err), CS_OK);
    assert_int_equal(kind, CS_FAMILY_ANNULUS);
    assert_int_equal(cs_family_kind_parse("lattise", &kind, &err), CS_ERR_INVALID);
    assert_string_equal(err.message, "unknown family 'lattise' (families: lattice, rhombic, annulus, ring)");
    assert_int_equal(cs_family_option_kinds("nx"), (1u << CS_FAMILY_LATTICE) | (1u << CS_FAMILY_RHOMBIC));
    assert_int_equal(cs_family_option_kinds("r-inner"), (1u << CS_FAMILY_ANNULUS) | (1u << CS_FAMILY_RING));
    assert_int_equal(cs_family_option_kinds("control-points"), 15u);
    assert_int_equal(cs_family_option_kinds("young"), 0u);
    assert_true(cs_family_option_is_flag("rhombic") && !cs_family_option_is_flag("nx"));

    cs_family_def d = cs_family_def_default(CS_FAMILY_LATTICE);
    assert_int_equal(set(&d, "nx", "7", &err), CS_OK);
    assert_int_equal(set(&d, "origin", "0.1,-0.2", &err), CS_OK);
    assert_true(d.nx == 7 && d.has_origin && d.origin[0] == 0.1 && d.origin[1] == -0.2);
    assert_int_equal(set(&d, "rhombic", NULL, &err), CS_OK);
    assert_true(d.rhombic);
    assert_int_equal(set(&d, "polar-edit", "twist:angle=10", &err), CS_OK);
    assert_int_equal(set(&d, "polar-edit", "profile:power=2", &err), CS_OK);
    assert_int_equal(d.npolar, 2);
    assert_true(d.polar[1].kind == CS_POLAR_PROFILE);
    static const char *const bad[][3] = {
        {"nx", "1", "option '--nx': '1' is not an integer in [2, 10000]"},
        {"nx", "2.5", "option '--nx': '2.5' is not an integer in [2, 10000]"},
        {"copies", "100001", "option '--copies': '100001' is not an integer in [2, 100000]"},
        {"control-points", "-1", "option '--control-points': '-1' is not an integer in [0, 100]"},
        {"dx", "-1", "option '--dx': '-1' is not a positive number"},
        {"twist", "0", "option '--twist': '0' is not a positive number"},
        {"rotation", "inf", "option '--rotation': 'inf' is not a number"},
        {"r-inner", "-1", "option '--r-inner': -1 must be >= 0"},
        {"seam-stub", "0.5", "option '--seam-stub': 0.5 is outside [0, 0.5)"},
        {"seam-stub", "-0.1", "option '--seam-stub': -0.1 is outside [0, 0.5)"},
        {"origin", "1", "option '--origin': '1' is not X,Y"},
        {"origin", "1,2,3", "option '--origin': '1,2,3' is not X,Y"},
        {"polar-edit", "swirl:a=1", "option '--polar-edit' 'swirl:a=1': unknown edit 'swirl' (edits: rbf, profile, twist)"},
        {"rhombic", "yes", "option '--rhombic' takes no value"},
        {"young", "1", "unknown family option 'young'"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i)
        if (set(&d, bad[i][0], bad[i][1], &err) != CS_ERR_INVALID || strcmp(err.message, bad[i][2]) != 0)
            fail_msg("--%s %s: '%s', expected '%s'", bad[i][0], bad[i][1], err.message, bad[i][2]);
    assert_true(d.nx == 7 && d.seam_stub == 0.25); /* refused values leave the definition as it was */
    cs_family_def_free(&d);
    assert_null(d.polar);
}

static void expect_refused(const cs_family_def *d, const char *message)
{
    cs_error err;
    cs_error_clear(&err);
    cs_layout L;
    assert_int_equal(cs_family_layout(d, &L, &err), CS_ERR_INVALID);
    if (strcmp(err.message, message) != 0) fail_msg("'%s', expected '%s'", err.message, message);
    assert_null(L.xy);
}

static void design_edit_family_rules(void **state)
{
    (void)state;
    cs_family_def d = cs_family_def_default(CS_FAMILY_ANNULUS);
    d.rhombic = true, d.nangular = 11;
    expect_refused(&d, "option '--nangular': 11 must be even with '--rhombic'");
    d = cs_family_def_default(CS_FAMILY_ANNULUS);
    d.r_inner = 0;
    expect_refused(&d, "option '--r-inner': 0 must be > 0 for an annulus");
    d.r_inner = 0.3, d.r_outer = 0.2;
    expect_refused(&d, "option '--r-outer': 0.2 must be above the inner radius 0.3");
    d = cs_family_def_default(CS_FAMILY_RING);
    d.r_inner = 0.4; /* the default outer radius, 0.3, is inside */
    expect_refused(&d, "option '--r-outer': 0.3 must be above the inner radius 0.4");
    d = cs_family_def_default(CS_FAMILY_RING);
    d.ncopies = 2, d.twist = 45;
    expect_refused(&d, "option '--twist': 45 deg is too small for 2 copies (needs at least 180/copies = 90 deg)");
    d = cs_family_def_default(CS_FAMILY_LATTICE);
    d.nx = 1; /* ranges are checked on a definition built in code too */
    expect_refused(&d, "option '--nx': '1' is not an integer in [2, 10000]");
    d.nx = 6, d.dy = NAN;
    expect_refused(&d, "option '--dy': 'nan' is not a positive number");
    /* a ring with r_inner = 0 is fine; nx is ignored by a ring */
    d = cs_family_def_default(CS_FAMILY_RING);
    d.r_inner = 0, d.nx = 0;
    cs_layout L;
    cs_error err;
    assert_int_equal(cs_family_layout(&d, &L, &err), CS_OK);
    assert_int_equal(L.ncurves, 16);
    cs_layout_free(&L);
}

/* ---------------------------------------------------------------------------------- */
/* Layouts through the library = the designs written by `cshell generate` */

typedef struct cli_case {
    const char *file;
    const char *family;
    const char *options[16]; /* name, value pairs (a flag: the name alone), NULL-terminated */
    const char *edits[6];
} cli_case;

#define EXD "examples/designs/"
#define DED "tests/data/design_edit/"
static const cli_case cli_cases[] = {
    {EXD "lattice_regular.json", "lattice", {"nx", "7", "ny", "7", "dx", "0.08", "dy", "0.08"}, {NULL}},
    {EXD "rhombic_mobius.json", "rhombic", {"nx", "9", "ny", "9", "dx", "0.06", "dy", "0.06", "control-points", "2"},
     {"mobius:height=0.1,rx=30,ry=15"}},
    {EXD "lattice_bff.json", "lattice", {"nx", "7", "ny", "7", "dx", "0.07", "dy", "0.07", "control-points", "2"},
     {"bff:corners=0,3,6,48,45,42"}},
    {EXD "lattice_harmonic.json", "lattice", {"nx", "7", "ny", "7", "dx", "0.07", "dy", "0.07", "control-points", "2"},
     {"harmonic:polygon=-0.25,-0.25;0.25,-0.25;0.15,0.24;0,0.44;-0.15,0.24,weights=cotan"}},
    {EXD "lattice_rbf.json", "lattice", {"nx", "7", "ny", "7", "dx", "0.07", "dy", "0.07", "control-points", "2"},
     {"rbf:strength=0.05,extent=0.12"}},
    {EXD "annulus.json", "annulus", {"seam", "nangular", "16", "nrings", "4", "r-inner", "0.12", "r-outer", "0.3"}, {NULL}},
    {EXD "ring_copies.json", "ring",
     {"copies", "6", "r-inner", "0.08", "r-outer", "0.3", "twist", "120", "power", "1.3", "control-points", "2"}, {NULL}},
    {EXD "lattice_pruned.json", "lattice", {"nx", "8", "ny", "8", "dx", "0.06", "dy", "0.06", "control-points", "2"},
     {"rbf:strength=0.06,extent=0.08", "drop-long:length=0.075", "remove:nodes=0,7"}},
    {DED "bff_scale.json", "lattice", {"nx", "5", "ny", "5", "control-points", "2"}, {"bff:scale=0.1,gradient=1,0"}},
    {DED "bff_disk.json", "rhombic", {"nx", "7", "ny", "7"}, {"bff:shape=disk"}},
    {DED "harmonic_meanvalue.json", "lattice", {"nx", "5", "ny", "5", "control-points", "2"},
     {"harmonic:polygon=-0.3,-0.3;0.3,-0.3;0.2,0.3;-0.2,0.3,weights=meanvalue"}},
    {DED "mobius_centre.json", "lattice", {"nx", "5", "ny", "4", "dx", "0.08", "rotation", "20"},
     {"mobius:height=0.05,rx=10,ry=5,radius=0.4,cx=0.1"}},
    {DED "composed.json", "lattice", {"nx", "6", "ny", "6", "control-points", "2"},
     {"bff:corners=0,5,35,30,angles=80,100,80,100", "mobius:height=0.1,rx=15", "rbf:strength=0.02,extent=0.1,x=0.01",
      "remove:nodes=0", "drop-long:length=0.3"}},
    {DED "polar.json", "annulus",
     {"nangular", "8", "nrings", "3", "r-inner", "0.1", "seam-stub", "0.1", "control-points", "2", "polar-edit",
      "twist:angle=30", "polar-edit", "rbf:strength=0.05,extent=0.5,theta=10,rho=1"},
     {"rbf:strength=0.01,extent=0.05,x=0.2"}},
    {DED "ring.json", "ring", {"copies", "5", "r-inner", "0", "twist", "100", "power", "1.5", "control-points", "2"}, {NULL}},
    {DED "rhombic_origin.json", "rhombic", {"nx", "5", "ny", "6", "dx", "0.07", "origin", "0.1,-0.2", "rotation", "30"},
     {"mobius:height=0.2,ry=20"}},
};

/* The layout of a case through the library's text interfaces. */
static void build_case(const cli_case *c, cs_layout *L)
{
    cs_error err;
    cs_family_kind kind;
    assert_int_equal(cs_family_kind_parse(c->family, &kind, &err), CS_OK);
    cs_family_def d = cs_family_def_default(kind);
    for (int i = 0; c->options[i]; i += cs_family_option_is_flag(c->options[i]) ? 1 : 2) {
        const char *value = cs_family_option_is_flag(c->options[i]) ? NULL : c->options[i + 1];
        if (cs_family_def_set(&d, c->options[i], value, &err) != CS_OK) fail_msg("%s: %s", c->file, err.message);
    }
    if (cs_family_layout(&d, L, &err) != CS_OK) fail_msg("%s: %s", c->file, err.message);
    cs_family_def_free(&d);
    for (int e = 0; c->edits[e]; ++e) {
        cs_edit ed = parse_ok(c->edits[e]);
        if (cs_edit_apply(L, &ed, &err) != CS_OK) fail_msg("%s: %s: %s", c->file, c->edits[e], err.message);
        cs_edit_free(&ed);
    }
}

/* The file holds numbers as the writer prints them (%.10g, magnitudes below 1e-13 as 0,
 * src/io/design_write.c): the library's q, printed the same way, must give the same text, and
 * in any case lie within the rounding of the 10th digit of the file's numbers. */
static bool same_written(double a, double b)
{
    char ta[32], tb[32];
    snprintf(ta, sizeof ta, "%.10g", fabs(a) < 1e-13 ? 0 : a);
    snprintf(tb, sizeof tb, "%.10g", fabs(b) < 1e-13 ? 0 : b);
    return !strcmp(ta, tb);
}

/* Nodes and offsets as in the file, and the same curves. */
static void compare_case(const cli_case *c, const cs_layout *L)
{
    cs_error err;
    cs_design_file *f = cs_design_file_load(c->file, &err);
    if (!f) fail_msg("%s", err.message);
    const cs_design *d = cs_design_file_design(f);
    assert_int_equal(cs_design_nnodes(d), L->nnodes);
    assert_int_equal(cs_design_ncurves(d), L->ncurves);
    assert_int_equal(cs_design_nsegments(d), cs_layout_nsegments(L));
    int64_t nq = cs_design_nvars(d), same = 0;
    assert_int_equal(nq, 2 * L->nnodes + L->control_points * cs_layout_nsegments(L));
    double *q = cs_malloc(sizeof(double) * (size_t)nq), worst = 0;
    cs_layout_q(L, q);
    const double *fq = cs_design_file_q(f);
    for (int64_t i = 0; i < nq; ++i) {
        same += same_written(q[i], fq[i]);
        worst = fmax(worst, fabs(q[i] - fq[i]) / (5e-10 * fabs(fq[i]) + 1e-13));
    }
    for (int64_t k = 0; k < L->ncurves; ++k) {
        const cs_design_curve *dc = cs_design_file_def(f)->curves + k;
        assert_int_equal(dc->nnodes, L->curves[k].nnodes);
        assert_memory_equal(dc->nodes, L->curves[k].nodes, sizeof(int64_t) * (size_t)dc->nnodes);
    }
    printf("    %-40s %3lld nodes, %3lld of %3lld numbers written alike, |q - q_file| <= %.2f x rounding\n", c->file,
           (long long)L->nnodes, (long long)same, (long long)nq, worst);
    if (!(worst <= 1)) fail_msg("%s: the library's layout differs from the file beyond its rounding (%.3g)", c->file, worst);
    if (same != nq) fail_msg("%s: %lld numbers written differently", c->file, (long long)(nq - same));
    cs_free(q);
    cs_design_file_destroy(&f);
}

static void design_edit_apply_as_cli(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof cli_cases / sizeof cli_cases[0]; ++i) {
        cs_layout L;
        build_case(&cli_cases[i], &L);
        compare_case(&cli_cases[i], &L);
        cs_layout_free(&L);
    }
}

/* Edits that do not fit the layout they meet. */
static void design_edit_apply_errors(void **state)
{
    (void)state;
    static const struct {
        const char *family, *edit, *message;
    } cases[] = {
        {"annulus", "bff", "needs a triangulated layout (the lattice families, before any topology edit)"},
        {"annulus", "harmonic:polygon=0,0;1,0;1,1", "edits: edit 0 needs a triangulated layout"},
        {"lattice", "bff:corners=0,5,14", "key 'corners': node 14 is not on the boundary of the layout"},
        {"lattice", "bff:corners=0,5,99", "key 'corners': node 99 is not on the boundary of the layout"},
        {"lattice", "remove:nodes=1,99", "key 'nodes': node 99 does not exist (nodes 0 to 35)"},
        {"lattice", "drop-long:length=0.01", NULL},
        {"lattice", "rbf:strength=-0.2,extent=0.15", "edits: edit 0 (rbf) folds the layout: cell"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        cs_error err;
        cs_family_kind kind;
        assert_int_equal(cs_family_kind_parse(cases[i].family, &kind, &err), CS_OK);
        cs_family_def d = cs_family_def_default(kind);
        cs_layout L;
        assert_int_equal(cs_family_layout(&d, &L, &err), CS_OK);
        cs_edit e = parse_ok(cases[i].edit);
        cs_error_clear(&err);
        assert_int_equal(cs_edit_apply(&L, &e, &err), CS_ERR_INVALID);
        printf("    %s + %s: %s\n", cases[i].family, cases[i].edit, err.message);
        if (cases[i].message && strncmp(err.message, cases[i].message, strlen(cases[i].message)) != 0)
            fail_msg("'%s', expected '%s...'", err.message, cases[i].message);
        cs_edit_free(&e);
        cs_layout_free(&L);
    }
}

int test_design_edit_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_edit_parse_kinds),     cmocka_unit_test(design_edit_parse_errors),
        cmocka_unit_test(design_edit_parse_nomem),     cmocka_unit_test(design_edit_round_trip),
        cmocka_unit_test(design_edit_check),           cmocka_unit_test(design_edit_polar),
        cmocka_unit_test(design_edit_family_options),  cmocka_unit_test(design_edit_family_rules),
        cmocka_unit_test(design_edit_apply_as_cli),    cmocka_unit_test(design_edit_apply_errors),
    };
    return cmocka_run_group_tests_name("design_edit", tests, NULL, NULL);
}
