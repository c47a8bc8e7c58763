/* Drawings: the DXF and SVG readers (entities, path commands, units, errors with the line) and
 * the curve network -> design import, round trip: the flat centrelines of the example designs'
 * layouts, drawn as DXF and SVG, import to the same joints and curves; errors name the curve. */
#include "test_util.h"

#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/drawing.h"
#include "cshell/fab.h"

#define EXD "examples/designs/"

/* A growing text buffer. */
typedef struct dw_text {
    char *s;
    size_t n, cap;
} dw_text;

static void dw_printf(dw_text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void dw_printf(dw_text *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (t->n + (size_t)k + 1 > t->cap) {
        t->cap = 2 * (t->n + (size_t)k + 1);
        t->s = cs_realloc(t->s, t->cap);
        assert_non_null(t->s);
    }
    va_start(ap, fmt);
    vsnprintf(t->s + t->n, (size_t)k + 1, fmt, ap);
    va_end(ap);
    t->n += (size_t)k;
}

/* The layout's centrelines (flat design, mm) as DXF LWPOLYLINEs or SVG paths (y down). */
static char *dw_centrelines(const cs_cut_layout *l, bool svg)
{
    dw_text t = {0};
    dw_printf(&t, svg ? "<svg xmlns=\"http://www.w3.org/2000/svg\">\n<!-- <path d=\"M 0 0 L 1 1\"/> -->\n"
                      : "0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n4\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n");
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        if (svg) dw_printf(&t, "<path stroke=\"#000\"\n d=\"M");
        else dw_printf(&t, "0\nLWPOLYLINE\n8\nC\n90\n%" PRId64 "\n70\n0\n", bm->ncenter);
        for (int64_t i = 0; i < bm->ncenter; ++i) {
            const double *p = bm->center + 2 * i;
            if (svg) dw_printf(&t, "%s%.17g,%.17g", i ? " L" : " ", p[0], -p[1]);
            else dw_printf(&t, "10\n%.17g\n20\n%.17g\n", p[0], p[1]);
        }
        dw_printf(&t, svg ? "\"/>\n" : "");
    }
    dw_printf(&t, svg ? "</svg>\n" : "0\nENDSEC\n0\nEOF\n");
    return t.s;
}

static void drawing_round_trip(void **state)
{
    (void)state;
    const char *ex[3] = {EXD "curved_lattice.json", EXD "ring.json", EXD "rhombic.json"};
    for (int e = 0; e < 3; ++e)
        for (int svg = 0; svg < 2; ++svg) {
            cs_error err;
            cs_error_clear(&err);
            cs_design_file *f = cs_design_file_load(ex[e], &err);
            assert_non_null(f);
            cs_cut_source src = {cs_design_file_def(f), cs_design_file_q(f), cs_design_file_families(f),
                                 cs_design_file_beam_width(f)};
            cs_cut_layout l;
            assert_int_equal(cs_cut_build(&src, NULL, &l, &err), CS_OK);
            char *text = dw_centrelines(&l, svg);
            cs_drawing d;
            cs_status st = svg ? cs_drawing_parse_svg(text, "c.svg", &d, &err) : cs_drawing_parse_dxf(text, "c.dxf", &d, &err);
            if (st != CS_OK) fail_msg("%s", err.message);
            assert_int_equal(d.ncurves, l.nbeams);
            cs_drawing_design g;
            if (cs_drawing_to_design(&d, 1e-5, 2, &g, &err) != CS_OK) fail_msg("%s: %s", ex[e], err.message);
            const cs_design *ds = cs_design_file_design(f);
            const double *q = cs_design_file_q(f);
            assert_int_equal(g.njoints, cs_design_njoints(ds));
            assert_int_equal(g.ncurves, cs_design_ncurves(ds));
            assert_int_equal(g.nnodes, cs_design_nnodes(ds));
            /* every node of the design is a node of the import, within 1e-9 m; curves through the same nodes */
            int64_t nn = g.nnodes, *map = cs_malloc(sizeof(int64_t) * (size_t)nn);
            assert_non_null(map);
            double worst = 0;
            for (int64_t n = 0; n < nn; ++n) {
                double best = INFINITY;
                for (int64_t m = 0; m < nn; ++m) {
                    double dd = hypot(g.xy[2 * m] - q[2 * n], g.xy[2 * m + 1] - q[2 * n + 1]);
                    if (dd < best) best = dd, map[n] = m;
                }
                worst = fmax(worst, best);
                /* a joint stays a joint */
                assert_int_equal(cs_design_node_joint(ds, n) >= 0, map[n] < g.njoints);
            }
            print_message("    %s (%s): %" PRId64 " joints, %" PRId64 " curves, nodes within %.3g m\n", ex[e],
                          svg ? "SVG" : "DXF", g.njoints, g.ncurves, worst);
            assert_true(worst < 1e-9);
            for (int64_t c = 0; c < g.ncurves; ++c) {
                const cs_design_curve *oc = &cs_design_file_def(f)->curves[c], *ic = &g.curves[c];
                assert_int_equal(oc->nnodes, ic->nnodes);
                for (int64_t i = 0; i < oc->nnodes; ++i) assert_int_equal(map[oc->nodes[i]], ic->nodes[i]);
                assert_int_equal(g.family[c], cs_design_file_families(f)[c]);
            }
            /* the imported design loads and lays out */
            cs_design_write_def w = cs_design_write_def_default();
            w.control_points = 2, w.nnodes = g.nnodes, w.xy = g.xy, w.ncurves = g.ncurves, w.curves = g.curves;
            w.offsets = g.offsets, w.width = 0.008, w.height = 0.002;
            char *json = cs_design_file_format_text(&w, &err);
            if (!json) fail_msg("%s", err.message);
            cs_design_file *f2 = cs_design_file_parse(json, "imported.json", &err);
            if (!f2) fail_msg("%s", err.message);
            cs_design_file_destroy(&f2);
            cs_free(json), cs_free(map), cs_free(text);
            cs_drawing_design_free(&g);
            cs_drawing_free(&d);
            cs_cut_free(&l);
            cs_design_file_destroy(&f);
        }
}

/* Parse text, expect status st and a message with want. */
static void drawing_expect(const char *text, bool svg, double tol, cs_status st, const char *want)
{
    cs_error err;
    cs_error_clear(&err);
    cs_drawing d;
    cs_status got = svg ? cs_drawing_parse_svg(text, "d", &d, &err) : cs_drawing_parse_dxf(text, "d", &d, &err);
    if (got == CS_OK) {
        cs_drawing_design g;
        got = cs_drawing_to_design(&d, tol, 1, &g, &err);
        if (got == CS_OK) cs_drawing_design_free(&g);
        cs_drawing_free(&d);
    }
    print_message("    %s\n", got == CS_OK ? "ok" : err.message);
    if (got != st || (want && !strstr(err.message, want))) fail_msg("status %d '%s', want %d '%s'", got, err.message, st, want);
}

static void drawing_readers(void **state)
{
    (void)state;
    /* DXF: LINE x2 crossing an ARC and a POLYLINE, in centimetres */
    const char *dxf = "0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n5\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n"
                      "0\nLINE\n8\n0\n10\n0\n20\n1\n11\n10\n21\n1\n"
                      "0\nLINE\n8\n0\n10\n0\n20\n3\n11\n10\n21\n3\n"
                      "0\nARC\n8\n0\n10\n-10\n20\n2\n40\n13\n50\n-30\n51\n30\n"
                      "0\nPOLYLINE\n8\n0\n66\n1\n70\n0\n0\nVERTEX\n8\n0\n10\n6\n20\n0\n0\nVERTEX\n8\n0\n10\n6.5\n20\n4\n0\nSEQEND\n"
                      "0\nENDSEC\n0\nEOF\n";
    cs_error err;
    cs_error_clear(&err);
    cs_drawing d;
    assert_int_equal(cs_drawing_parse_dxf(dxf, "d.dxf", &d, &err), CS_OK);
    assert_int_equal(d.ncurves, 4);
    assert_true(fabs(d.curves[0].xy[2] - 0.1) < 1e-15 && fabs(d.curves[0].xy[3] - 0.01) < 1e-15); /* cm -> m */
    assert_int_equal(d.curves[2].npoints, 31);                                                    /* 60 degrees */
    assert_true(fabs(hypot(d.curves[2].xy[0] + 0.1, d.curves[2].xy[1] - 0.02) - 0.13) < 1e-12);
    assert_int_equal(d.curves[3].npoints, 2);
    assert_non_null(strstr(d.curves[3].what, "POLYLINE at line"));
    cs_drawing_design g;
    assert_int_equal(cs_drawing_to_design(&d, 1e-5, 1, &g, &err), CS_OK);
    assert_int_equal(g.njoints, 4);
    assert_int_equal(g.nnodes, 4 + 8);
    assert_true(g.family[0] == g.family[1] && g.family[2] == g.family[3] && g.family[0] != g.family[2]);
    /* the arc's offset: its sagitta-like bulge between the two lines, about 0.42 mm */
    int64_t seg = 0;
    for (int64_t c = 0; c < 2; ++c) seg += g.curves[c].nnodes - 1;
    print_message("    arc segment offset %.6g m\n", g.offsets[seg + 1]);
    assert_true(fabs(g.offsets[seg + 1]) > 1e-4 && fabs(g.offsets[seg + 1]) < 1e-3);
    cs_drawing_design_free(&g);
    cs_drawing_free(&d);
    /* SVG: relative commands, H/V, a cubic, a polyline */
    const char *svg = "<svg><path d=\"M0,10 h100\"/><path d='m0 30 L100,30'/>"
                      "<path d=\"M20 0 C 25 10 15 30 20 40\"/><polyline points=\"60,0 60,40\"/></svg>";
    assert_int_equal(cs_drawing_parse_svg(svg, "d.svg", &d, &err), CS_OK);
    assert_int_equal(d.ncurves, 4);
    assert_true(fabs(d.curves[0].xy[3] + 0.01) < 1e-15); /* y down -> y up */
    assert_int_equal(d.curves[2].npoints, 17);
    assert_int_equal(cs_drawing_to_design(&d, 1e-5, 1, &g, &err), CS_OK);
    assert_int_equal(g.njoints, 4);
    cs_drawing_design_free(&g);
    cs_drawing_free(&d);
    /* a curve drawn in two pieces that go on straight is one curve; a corner is a joint */
    const char *pieces = "<svg><path d=\"M0 0 L50 1\"/><path d=\"M100 0 L50 1\"/><path d=\"M25 -10 L25 10\"/>"
                         "<path d=\"M75 -10 L75 10 L120 30\"/><path d=\"M120 30 L140 0\"/></svg>";
    assert_int_equal(cs_drawing_parse_svg(pieces, "p.svg", &d, &err), CS_OK);
    assert_int_equal(d.ncurves, 5);
    if (cs_drawing_to_design(&d, 1e-5, 1, &g, &err) != CS_OK) fail_msg("%s", err.message);
    print_message("    pieces: %" PRId64 " curves, %" PRId64 " joints, %" PRId64 " nodes\n", g.ncurves, g.njoints, g.nnodes);
    assert_int_equal(g.ncurves, 4);  /* 0 and 1 joined; 3 and 4 meet at a corner */
    assert_int_equal(g.njoints, 3);  /* two crossings and the corner */
    assert_int_equal(g.nnodes, 3 + 6); /* and six free ends */
    cs_drawing_design_free(&g);
    cs_drawing_free(&d);
    /* errors */
    drawing_expect("0\nSECTION\n2\nENTITIES\n0\nLINE\n10\nx\n", false, 1e-5, CS_ERR_PARSE, "d: line 8: group code 10: 'x' is not a number");
    drawing_expect("0\nSECTION\n2\nENTITIES\nfoo\nLINE\n", false, 1e-5, CS_ERR_PARSE, "d: line 5: 'foo' is not a group code");
    /* a polyline flag far outside any integer type (found by the DXF fuzzer) */
    drawing_expect("0\nSECTION\n2\nENTITIES\n0\nLWPOLYLINE\n70\n6.7e53\n", false, 1e-5, CS_ERR_PARSE,
                   "d: line 8: group code 70: flags '6.7e53' are not an integer in [0, 65535]");
    /* a section whose name comes after an entity: the entity is outside every section (a fuzzer finding) */
    drawing_expect("0\nSECTION\n0\nLWPOLYLINE\n2\nENTITIES\n10\n0\n20\n0\n0\nENDSEC\n", false, 1e-5, CS_ERR_INVALID, "the drawing has no curves");
    drawing_expect("0\nSECTION\n2\nENTITIES\n0\nLINE\n10\n0\n20\n0\n0\nENDSEC\n", false, 1e-5, CS_ERR_PARSE, "LINE without both points");
    drawing_expect("<svg><path d=\"M0 0 A 1 1 0 0 0 5 5\"/></svg>", true, 1e-5, CS_ERR_PARSE, "path command 'A' is not supported");
    drawing_expect("<svg><path d=\"M0 0 L 1\"/></svg>", true, 1e-5, CS_ERR_PARSE, "path command 'L': missing or bad numbers");
    drawing_expect("<svg></svg>", true, 1e-5, CS_ERR_INVALID, "the drawing has no curves");
    /* a triangle of three crossing lines: not two families, the message names a curve */
    drawing_expect("<svg><path d=\"M0 0 L100 100\"/>\n<path d=\"M100 0 L0 100\"/>\n<path d=\"M50 0 L50 100\"/></svg>", true,
                   1e-5, CS_ERR_INVALID, "more than two curves meet at (50, -50) mm");
    drawing_expect("<svg><path d=\"M0 0 L100 0\"/>\n<path d=\"M10 -10 L60 60\"/>\n<path d=\"M90 -10 L40 60\"/></svg>", true,
                   1e-5, CS_ERR_INVALID, "(path at line 3) crosses curve 1 (path at line 2) at");
    drawing_expect("<svg><path d=\"M0 0 L100 0\"/><path d=\"M0 10 L100 10\"/></svg>", true, 1e-5, CS_ERR_INVALID,
                   "curve 0 (path at line 1) crosses no other curve");
    drawing_expect("<svg><polygon points=\"0,0 10,0 10,10 0,10\"/><path d=\"M5 -5 L5 20\"/></svg>", true, 1e-5,
                   CS_ERR_INVALID, "curve 0 (polygon at line 1) is closed");
    drawing_expect("<svg><path d=\"M0 0 L10 0 L10 10 L0 10 L0 0.5\"/><path d=\"M0 0.5 L0 0\"/><path d=\"M5 -5 L5 20\"/></svg>",
                   true, 1e-5, CS_ERR_INVALID, "is closed");
}

int test_drawing_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(drawing_round_trip),
        cmocka_unit_test(drawing_readers),
    };
    return cmocka_run_group_tests_name("drawing", tests, NULL, NULL);
}
