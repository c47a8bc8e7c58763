/* Design files and cut layouts: the shipped example designs load (families, beam width, flat
 * linkage at rest with zero energy), every beam outline is one closed, counter-clockwise,
 * simple polygon holding its joint holes, the self-intersection test itself, strict
 * errors with JSON paths, the optimization inputs (target weights, boundary joints, yield
 * stress) and writing a loaded design back with new variables. */
#include "test_tmpdir.h"
#include "test_util.h"

#include <inttypes.h>
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cshell/design_format.h"
#include "cshell/fab.h"
#include "cshell/io.h"
#include "cshell/linkage.h"
#include "cshell/linkage_format.h"
#include "../fuzz/fuzz.h"

#define EXD "examples/designs/"

static const char *const design_format_examples[] = {EXD "curved_lattice.json", EXD "ring.json", EXD "rhombic.json"};
/* nodes, curves, joints of each example */
static const int64_t design_format_sizes[3][3] = {{32, 8, 16}, {32, 16, 32}, {25, 10, 25}};

static void design_format_examples_load(void **state)
{
    (void)state;
    for (int e = 0; e < 3; ++e) {
        cs_error err;
        cs_error_clear(&err);
        cs_design_file *f = cs_design_file_load(design_format_examples[e], &err);
        if (!f) fail_msg("%s: %s", design_format_examples[e], err.message);
        cs_design *d = cs_design_file_design(f);
        assert_int_equal(cs_design_nnodes(d), design_format_sizes[e][0]);
        assert_int_equal(cs_design_ncurves(d), design_format_sizes[e][1]);
        assert_int_equal(cs_design_njoints(d), design_format_sizes[e][2]);
        assert_true(fabs(cs_design_file_beam_width(f) - 0.008) < 1e-12);
        assert_true(fabs(cs_design_file_beam_thickness(f) - 0.002) < 1e-12);
        int64_t fam[2] = {0, 0};
        for (int64_t c = 0; c < cs_design_ncurves(d); ++c) ++fam[cs_design_file_family(f, c)];
        assert_int_equal(fam[0], fam[1]);
        assert_int_equal(cs_design_file_family(f, 0), 0);
        /* the flat linkage rests stress-free at the design's joints */
        cs_linkage_file *lf = cs_design_file_linkage(f, &err);
        if (!lf) fail_msg("%s: %s", design_format_examples[e], err.message);
        const cs_linkage_def *ld = cs_linkage_file_def(lf);
        assert_int_equal(ld->njoints, design_format_sizes[e][2]);
        assert_int_equal(ld->nsegments, cs_design_nsegments(d));
        const double *q = cs_design_file_q(f);
        for (int64_t n = 0; n < cs_design_nnodes(d); ++n) {
            int64_t j = cs_design_node_joint(d, n);
            if (j < 0) continue;
            assert_true(fabs(ld->joint_positions[3 * j] - q[2 * n]) < 1e-15);
            assert_true(fabs(ld->joint_positions[3 * j + 1] - q[2 * n + 1]) < 1e-15);
        }
        cs_linkage *lk = cs_linkage_file_create(lf, &err);
        if (!lk) fail_msg("%s: %s", design_format_examples[e], err.message);
        double E = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
        assert_true(E < 1e-12);
        cs_linkage_destroy(&lk);
        cs_linkage_file_destroy(&lf);
        /* the deploy hook gives the same linkage */
        lf = cs_design_or_linkage_load(design_format_examples[e], &err);
        assert_non_null(lf);
        assert_int_equal(cs_linkage_file_def(lf)->nsegments, cs_design_nsegments(d));
        cs_linkage_file_destroy(&lf);
        cs_design_file_destroy(&f);
        assert_null(f);
    }
}

/* Winding number of point p about the closed polygon. */
/* The flat beams of a design file. */
static cs_cut_source cut_source(const cs_design_file *f)
{
    return (cs_cut_source){cs_design_file_def(f), cs_design_file_q(f), cs_design_file_families(f),
                           cs_design_file_beam_width(f)};
}

static int winding(const double *xy, int64_t n, const double *p)
{
    int w = 0;
    for (int64_t i = 0; i < n; ++i) {
        const double *a = xy + 2 * i, *b = xy + 2 * ((i + 1) % n);
        double cr = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if (a[1] <= p[1] && b[1] > p[1] && cr > 0) ++w;
        if (a[1] > p[1] && b[1] <= p[1] && cr < 0) --w;
    }
    return w;
}

/* Distance from p to the polygon's boundary. */
static double boundary_distance(const double *xy, int64_t n, const double *p)
{
    double best = INFINITY;
    for (int64_t i = 0; i < n; ++i) {
        const double *a = xy + 2 * i, *b = xy + 2 * ((i + 1) % n);
        double ex = b[0] - a[0], ey = b[1] - a[1], l2 = ex * ex + ey * ey;
        double t = l2 > 0 ? ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / l2 : 0;
        t = fmax(0, fmin(1, t));
        best = fmin(best, hypot(a[0] + t * ex - p[0], a[1] + t * ey - p[1]));
    }
    return best;
}

static void design_format_outlines_closed_simple(void **state)
{
    (void)state;
    for (int e = 0; e < 3; ++e)
        for (int square = 0; square < 2; ++square) {
            cs_error err;
            cs_error_clear(&err);
            cs_design_file *f = cs_design_file_load(design_format_examples[e], &err);
            assert_non_null(f);
            cs_cut_def def = cs_cut_def_default();
            def.widen = 2, def.hole_diameter = 3.5, def.square_ends = square;
            def.packing = CS_CUT_PACK_BOXES; /* boxes apart, below (the nesting: test_fab.c) */
            cs_cut_layout l;
            cs_cut_source src = cut_source(f);
            assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
            assert_int_equal(l.nbeams, cs_design_ncurves(cs_design_file_design(f)));
            int64_t holes = 0;
            for (int64_t b = 0; b < l.nbeams; ++b) {
                const cs_cut_beam *bm = &l.beams[b];
                assert_true(bm->npoints > 100);
                /* closed: no long closing edge; every step short */
                double maxstep = 0, area = 0;
                for (int64_t i = 0; i < bm->npoints; ++i) {
                    const double *p = bm->outline + 2 * i, *q = bm->outline + 2 * ((i + 1) % bm->npoints);
                    maxstep = fmax(maxstep, hypot(q[0] - p[0], q[1] - p[1]));
                    area += 0.5 * (p[0] * q[1] - q[0] * p[1]);
                }
                assert_true(maxstep <= 2 * bm->max_half_width + 1e-9); /* at most a square cap's side */
                /* counter-clockwise, about length x width (plus caps and widening) */
                assert_true(area > 0.98 * bm->length * 8 && area < 1.15 * bm->length * 8 + 200);
                assert_false(bm->self_intersecting);
                assert_false(cs_cut_polygon_self_intersects(bm->outline, bm->npoints));
                assert_true(bm->min_radius > bm->max_half_width);
                assert_true(fabs(bm->max_half_width - 5) < 1e-9); /* 4 mm + widen / 2 */
                for (int64_t k = 0; k < bm->nholes; ++k) {
                    const double *c = bm->holes + 2 * k;
                    assert_int_equal(winding(bm->outline, bm->npoints, c), 1);
                    /* the widened beam leaves (width + widen - hole) / 2 of material round the hole */
                    assert_true(boundary_distance(bm->outline, bm->npoints, c) > 1.75 + 1.5);
                }
                assert_int_equal(winding(bm->outline, bm->npoints, bm->label_at), 1);
                for (int k = 0; k < 2; ++k) assert_true(bm->bbox[k] >= 0 && bm->bbox[k + 2] <= (k ? l.height : l.width));
                holes += bm->nholes;
            }
            /* every joint has a hole on each of its two beams */
            assert_int_equal(holes, 2 * cs_design_njoints(cs_design_file_design(f)));
            /* packed beams do not overlap (bounding boxes apart) */
            for (int64_t a = 0; a < l.nbeams; ++a)
                for (int64_t b = a + 1; b < l.nbeams; ++b) {
                    const double *p = l.beams[a].bbox, *q = l.beams[b].bbox;
                    assert_true(p[2] < q[0] || q[2] < p[0] || p[3] < q[1] || q[3] < p[1]);
                }
            cs_cut_free(&l);
            assert_int_equal(l.nbeams, 0);
            cs_design_file_destroy(&f);
        }
}

static void design_format_self_intersection(void **state)
{
    (void)state;
    const double square[] = {0, 0, 1, 0, 1, 1, 0, 1};
    const double bowtie[] = {0, 0, 1, 1, 1, 0, 0, 1};
    const double spike[] = {0, 0, 2, 0, 2, 1, 1, 1, 1, -1}; /* edge 3 crosses edge 0 */
    assert_false(cs_cut_polygon_self_intersects(square, 4));
    assert_true(cs_cut_polygon_self_intersects(bowtie, 4));
    assert_true(cs_cut_polygon_self_intersects(spike, 5));
}

/* ---------------------------------------------------------------------------------- */
/* Errors */

/* 2 + 2 curves crossing at nodes 0..3, free ends 4..11. */
static char *design_text(const char *top, const char *nodes, const char *curves)
{
    static const char *const def_nodes =
        "[[0,0],[0.1,0],[0,0.1],[0.1,0.1],[-0.05,0],[0.15,0],[-0.05,0.1],[0.15,0.1],[0,-0.05],[0,0.15],[0.1,-0.05],"
        "[0.1,0.15]]";
    static const char *const def_curves = "[[4,0,1,5],[6,2,3,7],[8,0,2,9],[10,1,3,11]]";
    char *s = cs_malloc(4096);
    snprintf(s, 4096,
             "{\"format\": \"cshell.design/1\", \"materials\": {\"m\": {\"E\": 3e9, \"nu\": 0.35}},\n"
             " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.008, \"height\": 0.002}},\n"
             " \"material\": \"m\", \"section\": \"s\", \"nodes\": %s, \"curves\": %s%s}",
             nodes ? nodes : def_nodes, curves ? curves : def_curves, top ? top : "");
    return s;
}

static void expect_error(const char *top, const char *nodes, const char *curves, cs_status st, const char *text)
{
    char *s = design_text(top, nodes, curves);
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_parse(s, "d.json", &err);
    if (f) fail_msg("no error for %s", s);
    if (err.status != st || !strstr(err.message, text))
        fail_msg("status %d, message '%s' (want %d, '%s')", err.status, err.message, st, text);
    cs_free(s);
}

static void design_format_errors(void **state)
{
    (void)state;
    char *s = design_text(", \"offsets\": [[0.01],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0],[-0.01]]", NULL, NULL);
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_parse(s, "d.json", &err);
    if (!f) fail_msg("%s", err.message);
    assert_int_equal(cs_design_nsegments(cs_design_file_design(f)), 12);
    assert_true(fabs(cs_design_file_q(f)[cs_design_offset_index(cs_design_file_design(f), 0)] - 0.01) < 1e-15);
    cs_cut_def def = cs_cut_def_default();
    def.hole_diameter = 8;
    cs_cut_layout l;
    cs_cut_source src = cut_source(f);
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "does not fit"));
    def.widen = 1;
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
    cs_cut_free(&l);
    /* options relative to the 8 mm beam: each failure names its member */
    const char *field = NULL;
    assert_int_equal(cs_cut_def_check(&def, 0.008, &field, &err), CS_OK);
    assert_null(field);
    cs_cut_def bad = def;
    bad.widen = 80.0001;
    assert_int_equal(cs_cut_def_check(&bad, 0.008, &field, &err), CS_ERR_INVALID);
    assert_string_equal(field, "widen");
    assert_non_null(strstr(err.message, "the widening 80.0001 mm is more than 10 times the beam width (8 mm)"));
    bad.widen = 80; /* at the bound: fine */
    assert_int_equal(cs_cut_def_check(&bad, 0.008, &field, &err), CS_OK);
    bad = def, bad.gap = 601;
    assert_int_equal(cs_cut_def_check(&bad, 0.008, &field, &err), CS_ERR_INVALID);
    assert_string_equal(field, "gap");
    bad = def, bad.hole_diameter = 9;
    assert_int_equal(cs_cut_def_check(&bad, 0.008, &field, &err), CS_ERR_INVALID);
    assert_string_equal(field, "hole_diameter");
    /* the size bound: steps of 0.1 µm would need 4 million points for a 205 mm beam */
    bad = def, bad.max_step = 1e-4;
    assert_int_equal(cs_cut_build(&src, &bad, &l, &err), CS_ERR_INVALID);
    print_message("    %s\n", err.message);
    assert_non_null(strstr(err.message, "layout: beam A1 is 205 mm long: its outline would need 4.38e+06"));
    assert_non_null(strstr(err.message, "points at 0.0001 mm steps (at most 500000)"));
    assert_null(l.beams);
    cs_design_file_destroy(&f);
    cs_free(s);
    /* a small design with a bulge tighter than the half width: the layout flags it */
    s = design_text(", \"offsets\": [[0.003],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0]]",
                    "[[0,0],[0.01,0],[0,0.01],[0.01,0.01],[-0.005,0],[0.015,0],[-0.005,0.01],[0.015,0.01],[0,-0.005],"
                    "[0,0.015],[0.01,-0.005],[0.01,0.015]]", NULL);
    f = cs_design_file_parse(s, "d.json", &err);
    if (!f) fail_msg("%s", err.message);
    src = cut_source(f);
    assert_int_equal(cs_cut_build(&src, NULL, &l, &err), CS_OK);
    assert_true(l.beams[0].min_radius < 4);
    assert_true(l.beams[0].self_intersecting);
    for (int64_t b = 1; b < l.nbeams; ++b) assert_false(l.beams[b].self_intersecting);
    cs_cut_free(&l);
    cs_design_file_destroy(&f);
    cs_free(s);

    expect_error(", \"colour\": 1", NULL, NULL, CS_ERR_PARSE, "d.json: colour: unknown key");
    expect_error(", \"control_points\": -1", NULL, NULL, CS_ERR_INVALID, "control_points");
    expect_error(NULL, NULL, "[[4,0,1,5],[6,2,3,12],[8,0,2,9],[10,1,3,11]]", CS_ERR_INVALID,
                 "curves[1][3]: node 12 does not exist");
    expect_error(NULL, NULL, "[[4,0,1,5],[6,2,3,7],[8,0,2,9],[10,1,3,11],[0,7]]", CS_ERR_INVALID,
                 "curves[4][0]: node 0 is already on curves 0 and 2");
    expect_error(NULL, NULL, "[[4,0,1,5],[6,2,3,7],[8,0,2,9],[10,1,3,11,1]]", CS_ERR_INVALID,
                 "curves[3][4]: the curve passes node 1 twice");
    expect_error(NULL, NULL, "[[4,0,5,1],[6,2,3,7],[8,0,2,9],[10,1,3,11]]", CS_ERR_INVALID,
                 "curves[0][2]: node 5 is on this curve only, but not at one of its ends");
    expect_error(NULL, NULL, "[[4,0,1,5],[6,2,3,7],[8,0,2,9],[1,3,11]]", CS_ERR_INVALID, "nodes[10]: the node is on no curve");
    expect_error(NULL, "[[0,0],[1,0],[0.5,1]]", "[[0,1],[1,2],[2,0]]", CS_ERR_INVALID,
                 "the curves are not bipartite");
    expect_error(NULL, "[[0,0],[0,0],[0,0.1],[0.1,0.1]]", "[[0,1],[2,3],[0,2],[1,3]]", CS_ERR_INVALID,
                 "curves[0][1]: zero-length segment");
    expect_error(", \"offsets\": [[0.01]]", NULL, NULL, CS_ERR_INVALID, "offsets: has 1 entries, but the design has 12");
    expect_error(", \"offsets\": [[0.01],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0],[1,2]]", NULL, NULL, CS_ERR_INVALID,
                 "offsets[11]: expected 1 offsets");
    expect_error(", \"offsets\": [[0.01],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0],[\"x\"]]", NULL, NULL, CS_ERR_PARSE,
                 "offsets[11][0]");
    expect_error(", \"actuation\": {\"nodes\": [0, 4]}", NULL, NULL, CS_ERR_INVALID,
                 "actuation.nodes[1]: node 4 is a free end");
    expect_error(", \"pin_node\": 40", NULL, NULL, CS_ERR_INVALID, "pin_node: node 40 does not exist");
    expect_error(", \"deployment\": {\"angle_deg\": 200}", NULL, NULL, CS_ERR_INVALID,
                 "deployment.angle_deg: 200 is outside (0, 180)");
    expect_error(", \"section\": \"t\"", NULL, NULL, CS_ERR_PARSE, "section");
    expect_error(NULL, "[[0,0],[0.1]]", NULL, CS_ERR_INVALID, "nodes[1]: expected 2 numbers");
    /* geometry relative to the median node spacing (0.05 m here): at most 1000 of them per
     * segment and offset, 1e9 from the origin; a far pair of nodes (the spacing then 0.075 m) */
    expect_error(NULL,
                 "[[0,0],[0.1,0],[0,0.1],[0.1,0.1],[-0.05,0],[0.15,0],[-0.05,0.1],[0.15,0.1],[0,-0.05],[0,0.15],"
                 "[0.1,-0.05],[0.1,1e6]]",
                 NULL, CS_ERR_INVALID,
                 "d.json: nodes[11]: [0.1, 1e+06] is 1e+06 m from its nearest neighbour on a curve (node 3), more than "
                 "1000 times the design's median node spacing (0.05 m)");
    expect_error(NULL, "[[0,0],[0.1,0],[60,0],[60.1,0],[0.1,-0.05],[0.1,0.05],[60,-0.05],[60,0.05]]",
                 "[[0,1,2,3],[4,1,5],[6,2,7]]", CS_ERR_INVALID,
                 "d.json: curves[0][2]: the segment from node 1 to node 2 is 59.9 m long, more than 1000 times the "
                 "design's median node spacing (0.05 m)");
    expect_error(", \"offsets\": [[0.01],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0],[-60]]", NULL, NULL, CS_ERR_INVALID,
                 "d.json: offsets[11][0]: -60 m is more than 1000 times the design's median node spacing (0.05 m)");
    expect_error(NULL,
                 "[[1e6,0],[1e6,0.1],[0,0.1],[0.1,0.1],[-0.05,0],[0.15,0],[-0.05,0.1],[0.15,0.1],[0,-0.05],[0,0.15],"
                 "[0.1,-0.05],[0.1,0.15]]",
                 NULL, CS_ERR_INVALID, "d.json: nodes[4]: [-0.05, 0] is 1e+06 m from its nearest neighbour on a "
                                       "curve (node 0), more than 1000 times the design's median node spacing (0.075 m)");
    {
        /* shift the default nodes by 1e8 in x: still resolved (1e-12 relative), but 2e9 spacings out */
        const char *pts[] = {"0,0", "0.1,0", "0,0.1", "0.1,0.1", "-0.05,0", "0.15,0", "-0.05,0.1", "0.15,0.1",
                             "0,-0.05", "0,0.15", "0.1,-0.05", "0.1,0.15"};
        char nodes[1024] = "[";
        for (int i = 0; i < 12; ++i) {
            double x = 0, y = 0;
            sscanf(pts[i], "%lf,%lf", &x, &y);
            snprintf(nodes + strlen(nodes), sizeof nodes - strlen(nodes), "%s[%.17g,%.17g]", i ? "," : "", 1e8 + x, y);
        }
        strcat(nodes, "]");
        expect_error(NULL, nodes, NULL, CS_ERR_INVALID,
                     "d.json: nodes[0]: [1e+08, 0] is more than 1e+09 times the design's median node spacing (0.05 m) "
                     "from the origin");
    }
    cs_error_clear(&err);
    assert_null(cs_design_file_parse("{\"format\": \"cshell.linkage/1\"}", "x.json", &err));
    assert_non_null(strstr(err.message, "x.json: format: unsupported format 'cshell.linkage/1'"));
    assert_null(cs_design_file_load("no/such/design.json", &err));
    assert_int_equal(err.status, CS_ERR_IO);
}


/* ---------------------------------------------------------------------------------- */
/* Optimization inputs: target weights, boundary joints, yield stress */

static cs_design_file *parse_ok(const char *text)
{
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_parse(text, "d.json", &err);
    if (!f) fail_msg("%s", err.message);
    return f;
}

static void design_format_target_weights(void **state)
{
    (void)state;
    /* absent: all 1 */
    char *s = design_text(NULL, NULL, NULL);
    cs_design_file *f = parse_ok(s);
    const double *w = cs_design_file_target_weights(f);
    assert_non_null(w);
    for (int i = 0; i < 12; ++i) assert_true(w[i] == 1);
    cs_design_file_destroy(&f);
    cs_free(s);
    /* given: read as they are; a free end (node 4) and joints (0, 1) may have weight 0 */
    s = design_text(", \"target_weights\": [0, 0, 2.5, 1, 0, 1, 1, 1, 1, 1, 1, 3]", NULL, NULL);
    f = parse_ok(s);
    w = cs_design_file_target_weights(f);
    static const double want[12] = {0, 0, 2.5, 1, 0, 1, 1, 1, 1, 1, 1, 3};
    for (int i = 0; i < 12; ++i) assert_true(w[i] == want[i]);
    cs_design_file_destroy(&f);
    cs_free(s);

    expect_error(", \"target_weights\": [1, 1, 1, -1, 1, 1, 1, 1, 1, 1, 1, 1]", NULL, NULL, CS_ERR_INVALID,
                 "d.json: target_weights[3]: must be >= 0, got -1");
    expect_error(", \"target_weights\": [1, 1, 1]", NULL, NULL, CS_ERR_INVALID,
                 "d.json: target_weights: has 3 entries, but the design has 12 nodes (one weight per node)");
    expect_error(", \"target_weights\": [1, 1, \"x\", 1, 1, 1, 1, 1, 1, 1, 1, 1]", NULL, NULL, CS_ERR_PARSE,
                 "d.json: target_weights[2]: ");
    expect_error(", \"target_weights\": 1", NULL, NULL, CS_ERR_PARSE, "d.json: target_weights: ");
    /* only the free ends (4..11) weighted: nothing to fit */
    expect_error(", \"target_weights\": [0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1]", NULL, NULL, CS_ERR_INVALID,
                 "d.json: target_weights: every joint has weight 0 (at least one joint needs a positive weight)");
    /* checked also where the optimization ignores them */
    expect_error(", \"target_weights\": [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, -0.5]", NULL, NULL, CS_ERR_INVALID,
                 "d.json: target_weights[11]: must be >= 0, got -0.5");
}

static void design_format_boundary_nodes(void **state)
{
    (void)state;
    /* 2 + 2 curves with free ends at all four ends: the free ends are skipped, so each of the
     * four joints is the first or last joint of its curves */
    char *s = design_text(NULL, NULL, NULL);
    cs_design_file *f = parse_ok(s);
    int joints = 0;
    for (int64_t n = -1; n <= 12; ++n) {
        bool joint = n >= 0 && n < cs_design_nnodes(cs_design_file_design(f)) &&
                     cs_design_node_joint(cs_design_file_design(f), n) >= 0;
        joints += joint;
        if (cs_design_file_boundary_node(f, n) != joint) fail_msg("node %" PRId64, n);
    }
    assert_int_equal(joints, 4);
    cs_design_file_destroy(&f);
    cs_free(s);
    /* the same 2 x 2 grid without free ends: every joint is a corner; a third row adds two
     * boundary joints (ends of the columns' curves), and node 3 stays one: the last joint of
     * curve [2, 3, 6] (6 is a free end) */
    s = design_text(NULL, "[[0,0],[0.1,0],[0,0.1],[0.1,0.1],[0,0.2],[0.1,0.2],[0.2,0.1]]",
                    "[[0,1],[2,3,6],[4,5],[0,2,4],[1,3,5]]");
    f = parse_ok(s);
    for (int64_t n = 0; n < 7; ++n)
        if (cs_design_file_boundary_node(f, n) != (n != 6)) fail_msg("node %" PRId64, n);
    assert_false(cs_design_file_boundary_node(f, 7));
    cs_design_file_destroy(&f);
    cs_free(s);
    /* rhombic.json: a 5 x 5 grid of joints, the 16 of its rim are boundary joints */
    cs_error err;
    f = cs_design_file_load(EXD "rhombic.json", &err);
    if (!f) fail_msg("%s", err.message);
    int count = 0;
    for (int64_t n = 0; n < 25; ++n) count += cs_design_file_boundary_node(f, n);
    assert_int_equal(count, 16);
    cs_design_file_destroy(&f);
}

static void design_format_yield_stress(void **state)
{
    (void)state;
    char *s = design_text(NULL, NULL, NULL);
    cs_design_file *f = parse_ok(s);
    assert_true(isnan(cs_design_file_yield_stress(f)));
    cs_design_file_destroy(&f);
    cs_free(s);
    /* the beams' material's, not another one's; the flat linkage (a linkage file) accepts it */
    static const char text[] =
        "{\"format\": \"cshell.design/1\", \"materials\": {\"a\": {\"E\": 2e9, \"nu\": 0.3, \"yield_stress\": 1e6},"
        " \"m\": {\"E\": 3e9, \"nu\": 0.35, \"yield_stress\": 5.5e7}},"
        " \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.008, \"height\": 0.002}},"
        " \"material\": \"m\", \"section\": \"s\", \"nodes\": [[0, 0], [0.1, 0], [0, 0.1]], \"curves\": [[1, 0], [2, 0]]}";
    f = parse_ok(text);
    assert_true(cs_design_file_yield_stress(f) == 5.5e7);
    cs_error err;
    cs_linkage_file *lf = cs_design_file_linkage(f, &err);
    if (!lf) fail_msg("%s", err.message);
    cs_linkage_file_destroy(&lf);
    cs_design_file_destroy(&f);
    /* a material of the linkage and scenario formats too (the shared reader) */
    s = design_text(NULL, NULL, NULL);
    char *m = strstr(s, "\"nu\": 0.35}");
    assert_non_null(m);
    char *t = cs_malloc(strlen(s) + 64);
    snprintf(t, strlen(s) + 64, "%.*s\"nu\": 0.35, \"yield_stress\": -1}%s", (int)(m - s), s, m + strlen("\"nu\": 0.35}"));
    cs_error_clear(&err);
    assert_null(cs_design_file_parse(t, "d.json", &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_string_equal(err.message, "d.json: materials.m.yield_stress: must be > 0, got -1");
    cs_free(t);
    cs_free(s);
}

/* The shipped fuzz seed with the optimization inputs loads (a rejected seed would fuzz only
 * the first checks of the reader). */
/* "symmetry": the 2 x 2 grid with stubs is its own half turn about (0.05, 0.05) once the second curve
 * of each family runs the other way; checked on reading; kept on writing only while q keeps it. */
static void design_format_symmetry(void **state)
{
    (void)state;
    const char *sym = ", \"symmetry\": {\"rotations\": 2, \"centre\": [0.05, 0.05]}";
    const char *turned = "[[4,0,1,5],[7,3,2,6],[8,0,2,9],[11,3,1,10]]";
    char *text = design_text(sym, NULL, turned);
    cs_design_file *f = parse_ok(text);
    const cs_design_symmetry *s = cs_design_file_symmetry(f);
    assert_non_null(s);
    assert_int_equal(cs_design_symmetry_nvars(s), 2 * 6 + 6);
    int64_t nq = cs_design_nvars(cs_design_file_design(f));
    double *q = cs_malloc(sizeof(double) * (size_t)nq);
    memcpy(q, cs_design_file_q(f), sizeof(double) * (size_t)nq);
    q[0] -= 0.01, q[2 * 3] += 0.01; /* node 0 and its copy, node 3, move together */
    char *out = cs_design_file_format_q(f, q, NULL);
    assert_non_null(out);
    assert_non_null(strstr(out, "\"symmetry\""));
    cs_free(out);
    q[2 * 3] -= 0.02; /* only node 0 moved: no longer symmetric */
    out = cs_design_file_format_q(f, q, NULL);
    assert_non_null(out);
    assert_null(strstr(out, "\"symmetry\""));
    cs_free(out), cs_free(q), cs_free(text);
    cs_design_file_destroy(&f);
    assert_null(cs_design_file_symmetry(f = parse_ok(text = design_text(NULL, NULL, turned))));
    cs_design_file_destroy(&f);
    cs_free(text);
    /* the default curves run along their copies backwards; other breaks name the node or the key */
    expect_error(sym, NULL, NULL, CS_ERR_INVALID, "d.json: symmetry: segment 0 (nodes 4 → 0) turned by 180 deg runs "
                 "backwards");
    expect_error(", \"symmetry\": {\"rotations\": 2, \"centre\": [0.05, 0.06]}", NULL, turned, CS_ERR_INVALID,
                 "symmetry: node 0 turned by 180 deg about (0.05, 0.06) lands on no node");
    expect_error(", \"symmetry\": {\"rotations\": 1}", NULL, turned, CS_ERR_INVALID, "symmetry.rotations");
    expect_error(", \"symmetry\": {\"rotations\": 2, \"axis\": 1}", NULL, turned, CS_ERR_PARSE, "axis");
    expect_error(", \"symmetry\": {\"centre\": [0, 0]}", NULL, turned, CS_ERR_PARSE, "rotations");
    expect_error(", \"offsets\": [[0.01],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0],[0]], "
                 "\"symmetry\": {\"rotations\": 2, \"centre\": [0.05, 0.05]}", NULL, turned, CS_ERR_INVALID,
                 "differs from that of its copy");
}

static void design_format_fuzz_seed(void **state)
{
    (void)state;
    cs_error err;
    cs_design_file *f = cs_design_file_load("fuzz/corpus/design/lattice_3x2_weights.json", &err);
    if (!f) fail_msg("%s", err.message);
    static const double want[6] = {2, 1, 2, 2, 0.5, 2};
    for (int i = 0; i < 6; ++i) assert_true(cs_design_file_target_weights(f)[i] == want[i]);
    assert_true(cs_design_file_yield_stress(f) == 8e7);
    for (int64_t n = 0; n < 6; ++n) assert_true(cs_design_file_boundary_node(f, n));
    cs_design_file_destroy(&f);
}

/* Closed curves: a curve repeating its first node at its end is closed (its seed, read by the fuzz
 * harness too); its flat linkage has closed rods and rests with zero energy; written back with new
 * variables it stays closed, bitwise; a closed curve of two nodes, a
 * node twice inside one, and a node on a closed curve alone are refused naming the field. */
static void design_format_closed_curves(void **state)
{
    (void)state;
    cs_error err;
    size_t n = 0;
    char *text = cs_read_file("fuzz/corpus/design/annulus_closed.json", &n, &err);
    if (!text) fail_msg("%s", err.message);
    assert_int_equal(csi_fuzz_design((const uint8_t *)text, n), 0);
    cs_design_file *f = cs_design_file_parse(text, "annulus_closed.json", &err);
    cs_free(text);
    if (!f) fail_msg("%s", err.message);
    cs_design *d = cs_design_file_design(f);
    assert_true(cs_design_curve_closed(d, 0) && cs_design_curve_closed(d, 1) && !cs_design_curve_closed(d, 2));
    assert_int_equal(cs_design_nsegments(d), 2 * 6 + 6);
    cs_linkage_file *lf = cs_design_file_linkage(f, &err);
    if (!lf) fail_msg("%s", err.message);
    cs_linkage *lk = cs_linkage_file_create(lf, &err);
    if (!lk) fail_msg("%s", err.message);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    printf("    flat linkage of the closed annulus: %lld rods, energy %.3e J (tol 1e-20)\n", (long long)cs_linkage_nrods(lk), e);
    assert_int_equal(cs_linkage_nrods(lk), 8);
    assert_true(e < 1e-20);
    const cs_linkage_def *ld = cs_linkage_file_def(lf);
    assert_int_equal(ld->segments[5].joint_end, ld->segments[0].joint_start);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&lf);
    /* written back with moved nodes: still closed, the variables bitwise */
    int64_t nq = cs_design_nvars(d);
    double *q = cs_malloc(sizeof(double) * (size_t)nq);
    memcpy(q, cs_design_file_q(f), sizeof(double) * (size_t)nq);
    q[0] += 0.01, q[2 * cs_design_nnodes(d)] = 0.003;
    char *out = cs_design_file_format_q(f, q, &err);
    if (!out) fail_msg("%s", err.message);
    assert_non_null(strstr(out, "[0, 1, 2, 3, 4, 5, 0]"));
    cs_design_file *g = cs_design_file_parse(out, "back.json", &err);
    cs_free(out);
    if (!g) fail_msg("%s", err.message);
    assert_true(cs_design_curve_closed(cs_design_file_design(g), 0));
    assert_memory_equal(cs_design_file_q(g), q, sizeof(double) * (size_t)nq);
    cs_design_file_destroy(&g);
    cs_free(q);
    cs_design_file_destroy(&f);
    /* a closed ring through the four joints of design_text, crossed by two curves with free ends */
    const char *nodes = "[[0,0],[0.1,0],[0.1,0.1],[0,0.1],[-0.05,-0.05],[0.15,0.15],[0.15,-0.05],[-0.05,0.15]]";
    char *ok = design_text(", \"offsets\": [[0.01],[0.01],[0.01],[0.01],[0],[0],[0],[0],[0],[0]]", nodes,
                           "[[0,1,2,3,0],[4,0,2,5],[6,1,3,7]]");
    cs_design_file *h = cs_design_file_parse(ok, "d.json", &err);
    cs_free(ok);
    if (!h) fail_msg("%s", err.message);
    assert_int_equal(cs_design_nsegments(cs_design_file_design(h)), 10);
    cs_design_file_destroy(&h);
    expect_error(NULL, nodes, "[[0,1,0],[4,0,2,5],[6,1,3,7]]", CS_ERR_INVALID,
                 "curves[0][2]: a closed curve (its first node repeated at the end) needs at least three nodes, got 2");
    expect_error(NULL, nodes, "[[0,1,0,2,3,0],[4,0,2,5],[6,1,3,7]]", CS_ERR_INVALID,
                 "curves[0][2]: the curve passes node 0 twice (a closed curve repeats its first node only at its end)");
    expect_error(NULL, "[[0,0],[0.1,0],[0.1,0.1],[0,0.1],[-0.05,-0.05],[0.15,0.15],[0.15,-0.05],[0.05,0.05]]",
                 "[[0,1,2,3,0],[4,0,2,5],[6,1,7]]", CS_ERR_INVALID,
                 "curves[0][3]: node 3 is on this closed curve only (a closed curve has no ends");
}

/* ---------------------------------------------------------------------------------- */
/* Writing back with new variables */

/* Every key of a other than nodes and offsets is in b with an equal value, and b has no other. */
static void expect_same_keys(const char *path_a, const char *path_b)
{
    json_error_t je;
    json_t *a = json_load_file(path_a, 0, &je), *b = json_load_file(path_b, 0, &je);
    assert_non_null(a), assert_non_null(b);
    assert_int_equal(json_object_size(a) + !json_object_get(a, "offsets"), json_object_size(b));
    const char *key;
    json_t *v;
    json_object_foreach (a, key, v) {
        if (strcmp(key, "nodes") == 0 || strcmp(key, "offsets") == 0) continue;
        if (!json_equal(v, json_object_get(b, key))) fail_msg("%s: key '%s' changed", path_b, key);
    }
    json_decref(a), json_decref(b);
}

static void design_format_write_q(void **state)
{
    (void)state;
    static const char *const files[] = {EXD "curved_lattice.json", EXD "ring.json", EXD "rhombic.json",
                                        "fuzz/corpus/design/lattice_3x2_weights.json"};
    char path[256];
    test_tmpdir_path("q.json", path, sizeof path);
    for (int e = 0; e < 4; ++e) {
        cs_error err;
        cs_design_file *f = cs_design_file_load(files[e], &err);
        if (!f) fail_msg("%s: %s", files[e], err.message);
        cs_design *d = cs_design_file_design(f);
        int64_t n = cs_design_nvars(d), nn = cs_design_nnodes(d);
        /* perturbed by a fraction of a millimetre, to values with no short decimal form */
        double *q = cs_malloc(sizeof(double) * (size_t)n);
        for (int64_t i = 0; i < n; ++i) q[i] = cs_design_file_q(f)[i] + 3e-4 * sin(1.7 * (double)i + 0.3) / 3;
        assert_true(n > 2 * nn);
        q[2 * nn] = -0.0; /* an offset: its sign bit is kept too */
        assert_int_equal(cs_design_file_write_q(f, q, path, &err), CS_OK);
        cs_design_file *g = cs_design_file_load(path, &err);
        if (!g) fail_msg("%s: %s", path, err.message);
        assert_int_equal(cs_design_nvars(cs_design_file_design(g)), n);
        assert_memory_equal(cs_design_file_q(g), q, sizeof(double) * (size_t)n);
        /* materials, sections, deployment, ... kept as the file had them */
        expect_same_keys(files[e], path);
        assert_string_equal(cs_design_file_name(g), cs_design_file_name(f));
        cs_rod_edge_props pf = cs_design_file_props(f), pg = cs_design_file_props(g);
        assert_memory_equal(&pf, &pg, sizeof pf);
        assert_memory_equal(cs_design_file_target_weights(g), cs_design_file_target_weights(f),
                            sizeof(double) * (size_t)nn);
        assert_memory_equal(cs_design_file_families(g), cs_design_file_families(f),
                            sizeof(int) * (size_t)cs_design_ncurves(d));
        /* the reloaded flat linkage is the one of the perturbed variables */
        cs_linkage_file *lf = cs_design_file_linkage(g, &err), *l0 = cs_design_file_linkage(f, &err);
        assert_non_null(lf), assert_non_null(l0);
        cs_linkage_deployment dg = cs_linkage_file_deployment(lf), df = cs_linkage_file_deployment(l0);
        assert_memory_equal(&dg, &df, sizeof dg);
        const cs_linkage_def *ld = cs_linkage_file_def(lf);
        cs_design_linkage dl;
        assert_int_equal(cs_design_to_linkage_def(d, q, &pf, &dl, &err), CS_OK);
        assert_int_equal(ld->njoints, dl.def.njoints);
        assert_int_equal(ld->nsegments, dl.def.nsegments);
        assert_memory_equal(ld->joint_positions, dl.joint_positions, sizeof(double) * 3 * (size_t)ld->njoints);
        for (int64_t s = 0; s < ld->nsegments; ++s) {
            assert_int_equal(ld->segments[s].npoints, dl.segments[s].npoints);
            assert_memory_equal(ld->segments[s].points, dl.segments[s].points,
                                sizeof(double) * 3 * (size_t)ld->segments[s].npoints);
        }
        cs_design_linkage_free(&dl);
        cs_linkage_file_destroy(&lf), cs_linkage_file_destroy(&l0);
        /* the text itself: the same as written, deterministic */
        char *t1 = cs_design_file_format_q(f, q, &err), *t2 = cs_design_file_format_q(g, cs_design_file_q(g), &err);
        assert_non_null(t1), assert_non_null(t2);
        assert_string_equal(t1, t2);
        char *disk = cs_read_file(path, NULL, &err);
        assert_string_equal(disk, t1);
        cs_free(disk), cs_free(t1), cs_free(t2);
        cs_design_file_destroy(&g);
        unlink(path);

        /* a degenerate q: node 1 of the first segment onto node 0: nothing is written */
        const cs_design_curve *c0 = &cs_design_file_def(f)->curves[0];
        int64_t a = c0->nodes[0], b = c0->nodes[1];
        q[2 * b] = q[2 * a], q[2 * b + 1] = q[2 * a + 1];
        cs_error_clear(&err);
        assert_int_equal(cs_design_file_write_q(f, q, path, &err), CS_ERR_INVALID);
        char want[160];
        snprintf(want, sizeof want, "%s: curves[0][1]: zero-length segment: nodes %" PRId64 " and %" PRId64, files[e],
                 a, b);
        if (!strstr(err.message, want)) fail_msg("'%s' (want '%s')", err.message, want);
        assert_int_equal(access(path, F_OK), -1);
        assert_null(cs_design_file_format_q(f, q, &err));
        /* not finite */
        q[2 * b] = NAN;
        assert_int_equal(cs_design_file_write_q(f, q, path, &err), CS_ERR_INVALID);
        snprintf(want, sizeof want, "%s: design variable q[%" PRId64 "] is not finite (nan)", files[e], 2 * b);
        assert_string_equal(err.message, want);
        assert_int_equal(access(path, F_OK), -1);
        assert_int_equal(test_tmpdir_count("q"), 0); /* nor a staging file */
        assert_int_equal(cs_design_file_write_q(f, cs_design_file_q(f), NULL, &err), CS_ERR_INVALID);
        assert_null(cs_design_file_format_q(NULL, q, &err));
        assert_int_equal(err.status, CS_ERR_INVALID);
        cs_free(q);
        cs_design_file_destroy(&f);
    }
}

/* A file with k = 0 and no offsets keeps having none; one with k = 0 and empty offset lists
 * keeps them. */
static void design_format_write_q_no_offsets(void **state)
{
    (void)state;
    for (int with = 0; with < 2; ++with) {
        char *s = design_text(with ? ", \"control_points\": 0, \"offsets\": [[],[],[],[],[],[],[],[],[],[],[],[]]"
                                   : ", \"control_points\": 0",
                              NULL, NULL);
        cs_design_file *f = parse_ok(s);
        cs_error err;
        char *t = cs_design_file_format_q(f, cs_design_file_q(f), &err);
        if (!t) fail_msg("%s", err.message);
        assert_true((strstr(t, "\"offsets\"") != NULL) == with);
        cs_design_file *g = parse_ok(t);
        assert_memory_equal(cs_design_file_q(g), cs_design_file_q(f), sizeof(double) * 24);
        cs_design_file_destroy(&g);
        cs_design_file_destroy(&f);
        cs_free(t);
        cs_free(s);
    }
}

int test_design_format_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(design_format_examples_load),
        cmocka_unit_test(design_format_outlines_closed_simple),
        cmocka_unit_test(design_format_self_intersection),
        cmocka_unit_test(design_format_errors),
        cmocka_unit_test(design_format_target_weights),
        cmocka_unit_test(design_format_boundary_nodes),
        cmocka_unit_test(design_format_yield_stress),
        cmocka_unit_test(design_format_symmetry),
        cmocka_unit_test(design_format_fuzz_seed),
        cmocka_unit_test(design_format_closed_curves),
        cmocka_unit_test(design_format_write_q),
        cmocka_unit_test(design_format_write_q_no_offsets),
    };
    return cmocka_run_group_tests_name("design_format", tests, test_tmpdir_setup, test_tmpdir_teardown);
}
