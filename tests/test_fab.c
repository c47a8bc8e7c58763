/* Fabrication sheets: joint IDs on the holes (the same on both beams of a joint), beam names per
 * family, the flat-to-sheet placement of every beam, packing on a bed (every beam inside its
 * sheet, no two overlapping, an error naming a beam that fits nowhere), true-shape nesting (no
 * two outlines closer than the gap, exactly), the stroke font, the
 * colour options, the cause of a crossing outline, and the flat opening angle. */
#include "test_tmpdir.h"
#include "test_util.h"

#include <inttypes.h>
#include <stdio.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/fab.h"
#include "fab/fab_internal.h"

#define EXD "examples/designs/"

static const char *const fab_examples[] = {EXD "curved_lattice.json", EXD "ring.json", EXD "rhombic.json"};

static cs_cut_source fab_source(const cs_design_file *f)
{
    return (cs_cut_source){cs_design_file_def(f), cs_design_file_q(f), cs_design_file_families(f),
                           cs_design_file_beam_width(f)};
}

/* The design file at path (it must load) and its beams as a cut source. */
static cs_design_file *fab_load(const char *path, cs_cut_source *src)
{
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_load(path, &err);
    if (!f) fail_msg("%s: %s", path, err.message);
    *src = fab_source(f);
    return f;
}

/* Layout of example e with def; the design file is returned in *f. */
static void fab_build(const char *path, const cs_cut_def *def, cs_design_file **f, cs_cut_layout *l)
{
    cs_error err;
    cs_cut_source src;
    *f = fab_load(path, &src);
    if (cs_cut_build(&src, def, l, &err) != CS_OK) fail_msg("%s: %s", path, err.message);
}

static void fab_joint_ids(void **state)
{
    (void)state;
    for (int e = 0; e < 3; ++e) {
        cs_design_file *f;
        cs_cut_layout l;
        fab_build(fab_examples[e], NULL, &f, &l);
        const cs_design *d = cs_design_file_design(f);
        int64_t nj = cs_design_njoints(d), count[2] = {0, 0};
        int64_t *on = cs_calloc((size_t)nj, 2 * sizeof *on); /* per joint: beams of A, of B */
        assert_non_null(on);
        for (int64_t b = 0; b < l.nbeams; ++b) {
            const cs_cut_beam *bm = &l.beams[b];
            char want[24];
            snprintf(want, sizeof want, "%c%" PRId64, bm->family ? 'B' : 'A', ++count[bm->family]);
            assert_string_equal(bm->label, want); /* per family from 1, in curve order */
            assert_int_equal(bm->nholes, bm->njoints);
            assert_int_equal(bm->nlabels, 1 + bm->njoints);
            assert_string_equal(bm->labels[0].text, bm->label);
            for (int64_t k = 0; k < bm->njoints; ++k) {
                int64_t j = bm->joint_id[k];
                assert_true(j >= 0 && j < nj);
                ++on[2 * j + bm->family];
                char id[24];
                snprintf(id, sizeof id, "%" PRId64, j);
                assert_string_equal(bm->labels[1 + k].text, id);
                if (k > 0) assert_true(bm->joint_s[k] > bm->joint_s[k - 1]);
                /* the placement maps the joint in the design onto its hole */
                const double *t = bm->to_sheet, *p = bm->joint_flat + 2 * k, *h = bm->holes + 2 * k;
                double x = t[0] * p[0] + t[1] * p[1] + t[2], y = t[3] * p[0] + t[4] * p[1] + t[5];
                assert_true(hypot(x - h[0], y - h[1]) < 1e-9);
                /* a rotation: orthonormal, not mirrored */
                assert_true(fabs(t[0] * t[4] - t[1] * t[3] - 1) < 1e-12);
                /* the joint's ID is engraved near its hole, inside the beam's bounding box */
                const cs_cut_label *lb = &bm->labels[1 + k];
                double dist = hypot(lb->at[0] - h[0], lb->at[1] - h[1]);
                assert_true(dist > 0.5 * l.hole_diameter && dist < 0.5 * l.hole_diameter + 3 * lb->height);
            }
        }
        for (int64_t j = 0; j < nj; ++j) assert_true(on[2 * j] == 1 && on[2 * j + 1] == 1);
        /* the joints' IDs are the design's: joint of the curve's node */
        for (int64_t b = 0; b < l.nbeams; ++b) {
            const cs_design_curve *c = &cs_design_file_def(f)->curves[b];
            int64_t k = 0;
            for (int64_t n = 0; n < c->nnodes; ++n) {
                int64_t j = cs_design_node_joint(d, c->nodes[n]);
                if (j >= 0) assert_int_equal(l.beams[b].joint_id[k++], j);
            }
            assert_int_equal(k, l.beams[b].njoints);
        }
        cs_free(on);
        cs_cut_free(&l);
        cs_design_file_destroy(&f);
    }
}

static void fab_packing(void **state)
{
    (void)state;
    cs_cut_def def = cs_cut_def_default();
    def.sheet_width = 600, def.sheet_height = 400, def.packing = CS_CUT_PACK_BOXES;
    for (int e = 0; e < 3; ++e) {
        cs_design_file *f;
        cs_cut_layout l;
        fab_build(fab_examples[e], &def, &f, &l);
        assert_true(l.width == 600 && l.height == 400);
        double area = 0, rects = 0;
        for (int64_t b = 0; b < l.nbeams; ++b) {
            const cs_cut_beam *bm = &l.beams[b];
            assert_true(bm->sheet >= 0 && bm->sheet < l.nsheets);
            assert_true(bm->bbox[0] >= def.gap - 1e-9 && bm->bbox[1] >= def.gap - 1e-9);
            assert_true(bm->bbox[2] <= 600 - def.gap + 1e-9 && bm->bbox[3] <= 400 - def.gap + 1e-9);
            area += bm->area, rects += (bm->bbox[2] - bm->bbox[0]) * (bm->bbox[3] - bm->bbox[1]);
            for (int64_t c = b + 1; c < l.nbeams; ++c) { /* apart by the gap on the same sheet */
                const double *p = bm->bbox, *q = l.beams[c].bbox;
                if (l.beams[c].sheet != bm->sheet) continue;
                assert_true(p[2] + def.gap <= q[0] + 1e-9 || q[2] + def.gap <= p[0] + 1e-9 ||
                            p[3] + def.gap <= q[1] + 1e-9 || q[3] + def.gap <= p[1] + 1e-9);
            }
        }
        double sum = 0;
        for (int64_t s = 0; s < l.nsheets; ++s) sum += l.sheet_area[s];
        assert_true(fabs(sum - area) < 1e-6 * area);
        /* no more sheets than the rectangles need, one more at most (packing of the usable area) */
        double usable = 590.0 * 390;
        print_message("    %s: %" PRId64 " sheet(s), rectangles %.1f %% and outlines %.1f %% of the sheets\n",
                      fab_examples[e], l.nsheets, 100 * rects / (usable * (double)l.nsheets),
                      100 * area / (600.0 * 400 * (double)l.nsheets));
        assert_true((double)l.nsheets <= ceil(rects / usable) + 1);
        if (e == 1) assert_int_equal(l.nsheets, 2); /* 16 ring beams of 287 x 57 mm: 12 on one sheet */
        cs_cut_free(&l);
        cs_design_file_destroy(&f);
    }
    /* a bed too small for the ring's beams in any orientation: an error naming the first */
    cs_error err;
    cs_cut_source src;
    cs_design_file *f = fab_load(fab_examples[1], &src);
    cs_cut_layout l;
    def.sheet_width = 200, def.sheet_height = 200;
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_ERR_INVALID);
    print_message("    %s\n", err.message);
    assert_non_null(strstr(err.message, "layout: beam A1 ("));
    assert_non_null(strstr(err.message, "fits the 200 x 200 mm sheet in no orientation"));
    assert_null(l.beams);
    /* diagonal: the 287 x 57 mm beams fit a 260 x 260 mm bed only turned (about 45 degrees) */
    def.sheet_width = 260, def.sheet_height = 260;
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
    for (int64_t b = 0; b < l.nbeams; ++b) {
        const double *p = l.beams[b].bbox;
        assert_true(p[0] >= 5 - 1e-9 && p[1] >= 5 - 1e-9 && p[2] <= 255 + 1e-9 && p[3] <= 255 + 1e-9);
        if (b == 0) print_message("    ring beams on a 260 x 260 mm bed: %.1f x %.1f mm\n", p[2] - p[0], p[3] - p[1]);
        assert_true(p[2] - p[0] < 280 && p[3] - p[1] < 280); /* turned: 287 mm end to end */
    }
    assert_int_equal(l.nsheets, 16); /* one a sheet */
    cs_cut_free(&l);
    /* no bed height: one sheet; a beam wider than the strip widens it */
    def = cs_cut_def_default();
    def.packing = CS_CUT_PACK_BOXES;
    def.sheet_width = 50; /* the beams are 57.1 mm wide at their narrowest */
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
    assert_int_equal(l.nsheets, 1);
    print_message("    a 50 mm strip widens to %.3f mm\n", l.width);
    assert_true(fabs(l.width - (57.1 + 10)) < 0.1);
    cs_cut_free(&l);
    def.sheet_height = -1;
    const char *field = NULL;
    assert_int_equal(cs_cut_def_check(&def, 0.008, &field, &err), CS_ERR_INVALID);
    assert_string_equal(field, "sheet_height");
    cs_design_file_destroy(&f);
}

/* Squared distance from p to segment ab. */
static double fab_point_seg2(const double *p, const double *a, const double *b)
{
    double ex = b[0] - a[0], ey = b[1] - a[1], len2 = ex * ex + ey * ey;
    double t = len2 > 0 ? ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / len2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double dx = a[0] + t * ex - p[0], dy = a[1] + t * ey - p[1];
    return dx * dx + dy * dy;
}

/* Distance between segments ab and cd: 0 when they cross, else the nearest endpoint-segment pair. */
static double fab_seg_distance(const double *a, const double *b, const double *c, const double *d)
{
    double s1 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    double s2 = (b[0] - a[0]) * (d[1] - a[1]) - (b[1] - a[1]) * (d[0] - a[0]);
    double s3 = (d[0] - c[0]) * (a[1] - c[1]) - (d[1] - c[1]) * (a[0] - c[0]);
    double s4 = (d[0] - c[0]) * (b[1] - c[1]) - (d[1] - c[1]) * (b[0] - c[0]);
    if (s1 * s2 < 0 && s3 * s4 < 0) return 0;
    double m = fab_point_seg2(a, c, d);
    m = fmin(m, fab_point_seg2(b, c, d)), m = fmin(m, fab_point_seg2(c, a, b)), m = fmin(m, fab_point_seg2(d, a, b));
    return sqrt(m);
}

/* Even-odd test of point p against the closed polygon xy (n points). */
static bool fab_inside(const double *xy, int64_t n, const double *p)
{
    int crossings = 0;
    for (int64_t i = 0; i < n; ++i) {
        const double *a = xy + 2 * i, *b = xy + 2 * ((i + 1) % n);
        if ((a[1] <= p[1]) == (b[1] <= p[1])) continue;
        crossings += a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]) > p[0];
    }
    return crossings % 2;
}

/* Point p is in beam b's material: inside its outline, not in a ring's hole. */
static bool fab_in_material(const cs_cut_beam *b, const double *p)
{
    return fab_inside(b->outline, b->npoints, p) && !(b->ninner > 0 && fab_inside(b->inner, b->ninner, p));
}

/* Edge e of beam b: its outline's 0 .. npoints - 1, then a ring's inner loop's. */
static void fab_edge(const cs_cut_beam *b, int64_t e, const double **u, const double **v)
{
    const double *P = e < b->npoints ? b->outline : b->inner;
    int64_t n = e < b->npoints ? b->npoints : b->ninner, i = e < b->npoints ? e : e - b->npoints;
    *u = P + 2 * i, *v = P + 2 * ((i + 1) % n);
}

/* The smallest distance between two beams' outlines (a ring's two loops; every edge pair whose
 * boxes come within reach of each other, by brute force), -1 when one lies in the other's
 * material (in a ring's hole is not). */
static double fab_outline_distance(const cs_cut_beam *p, const cs_cut_beam *q, double reach)
{
    const double *bp = p->bbox, *bq = q->bbox;
    if (bp[0] > bq[2] + reach || bq[0] > bp[2] + reach || bp[1] > bq[3] + reach || bq[1] > bp[3] + reach)
        return INFINITY;
    if (fab_in_material(q, p->outline) || fab_in_material(p, q->outline)) return -1;
    double best = INFINITY;
    for (int64_t i = 0; i < p->npoints + p->ninner; ++i) {
        const double *a, *b;
        fab_edge(p, i, &a, &b);
        double lo[2] = {fmin(a[0], b[0]) - reach, fmin(a[1], b[1]) - reach};
        double hi[2] = {fmax(a[0], b[0]) + reach, fmax(a[1], b[1]) + reach};
        if (hi[0] < bq[0] || lo[0] > bq[2] || hi[1] < bq[1] || lo[1] > bq[3]) continue;
        for (int64_t j = 0; j < q->npoints + q->ninner; ++j) {
            const double *c, *d;
            fab_edge(q, j, &c, &d);
            if (fmax(c[0], d[0]) < lo[0] || fmin(c[0], d[0]) > hi[0] || fmax(c[1], d[1]) < lo[1] ||
                fmin(c[1], d[1]) > hi[1])
                continue;
            best = fmin(best, fab_seg_distance(a, b, c, d));
        }
    }
    return best;
}

/* A nested layout: every outline inside its sheet less the margins, every two on a sheet at least
 * the gap apart (exact, edge by edge) and neither inside the other; returns the smallest distance. */
static double fab_check_nested(const cs_cut_layout *l, double gap, const char *name)
{
    double closest = INFINITY;
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        assert_true(bm->sheet >= 0 && bm->sheet < l->nsheets);
        assert_true(bm->bbox[0] >= gap - 1e-9 && bm->bbox[1] >= gap - 1e-9);
        assert_true(bm->bbox[2] <= l->width - gap + 1e-9 && bm->bbox[3] <= l->height - gap + 1e-9);
        for (int64_t c = b + 1; c < l->nbeams; ++c) {
            if (l->beams[c].sheet != bm->sheet) continue;
            double d = fab_outline_distance(bm, &l->beams[c], 2 * gap);
            if (!(d >= gap - 1e-9))
                fail_msg("%s: beams %s and %s on sheet %" PRId64 " are %g mm apart (gap %g mm)", name, bm->label,
                         l->beams[c].label, bm->sheet + 1, d, gap);
            closest = fmin(closest, d);
        }
    }
    return closest;
}

/* True-shape nesting: on the shipped examples no more sheets than the boxes need (the ring's 16
 * beams on one 600 x 400 mm sheet instead of two), every outline inside its sheet, every two at
 * least the gap apart and slid until some two touch at the gap; beams turned to fit a diagonal;
 * the strip widens to a beam wider than it; a beam fitting no orientation is an error naming it. */
static void fab_nesting(void **state)
{
    (void)state;
    static const char *const examples[] = {EXD "curved_lattice.json", EXD "ring.json", EXD "rhombic.json",
                                           EXD "ring_copies.json", EXD "lattice_harmonic.json"};
    for (int e = 0; e < 5; ++e) {
        cs_cut_def def = cs_cut_def_default();
        def.sheet_width = 600, def.sheet_height = 400, def.gap = e == 2 ? 2 : 5;
        cs_design_file *f;
        cs_cut_layout shapes, boxes;
        fab_build(examples[e], &def, &f, &shapes);
        def.packing = CS_CUT_PACK_BOXES;
        cs_cut_source src = fab_source(f);
        cs_error err;
        assert_int_equal(cs_cut_build(&src, &def, &boxes, &err), CS_OK);
        double closest = fab_check_nested(&shapes, def.gap, examples[e]), area = 0, sum = 0;
        for (int64_t b = 0; b < shapes.nbeams; ++b) area += shapes.beams[b].area;
        for (int64_t s = 0; s < shapes.nsheets; ++s) sum += shapes.sheet_area[s];
        assert_true(fabs(sum - area) < 1e-9 * area);
        print_message("    %s: shapes %" PRId64 " sheet(s), boxes %" PRId64 "; closest outlines %.6f mm (gap %g)\n",
                      examples[e], shapes.nsheets, boxes.nsheets, closest, def.gap);
        assert_true(shapes.nsheets <= boxes.nsheets);
        if (e == 1) assert_true(shapes.nsheets == 1 && boxes.nsheets == 2);
        if (shapes.nbeams > shapes.nsheets) assert_true(closest < def.gap + 0.01); /* slid into contact */
        cs_cut_free(&shapes), cs_cut_free(&boxes);
        cs_design_file_destroy(&f);
    }
    cs_error err;
    cs_cut_source src;
    cs_design_file *f = fab_load(fab_examples[1], &src);
    cs_cut_layout l;
    cs_cut_def def = cs_cut_def_default();
    /* the 287 x 57 mm ring beams fit a 260 x 260 mm bed only turned, and then nest two or more a sheet */
    def.sheet_width = 260, def.sheet_height = 260;
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
    fab_check_nested(&l, def.gap, "ring on 260 x 260");
    print_message("    ring beams on 260 x 260 mm beds: %" PRId64 " sheets (boxes: 16)\n", l.nsheets);
    assert_true(l.nsheets < 16);
    cs_cut_free(&l);
    /* the default strip: one sheet, as wide as asked, the beams nested */
    def = cs_cut_def_default();
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
    assert_int_equal(l.nsheets, 1);
    assert_true(l.width <= 600 + 1e-9);
    fab_check_nested(&l, def.gap, "ring strip");
    print_message("    ring on a 600 mm strip: %.1f x %.1f mm\n", l.width, l.height);
    cs_cut_free(&l);
    def.sheet_width = 50; /* the beams are 57.1 mm wide at their narrowest: the strip widens */
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
    assert_true(fabs(l.width - (57.1 + 10)) < 0.1);
    fab_check_nested(&l, def.gap, "ring narrow strip");
    cs_cut_free(&l);
    def.sheet_width = 200, def.sheet_height = 200;
    assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "layout: beam A1 ("));
    assert_null(l.beams);
    def = cs_cut_def_default();
    def.packing = (cs_cut_packing)7;
    const char *field = NULL;
    assert_int_equal(cs_cut_def_check(&def, 0.008, &field, &err), CS_ERR_INVALID);
    assert_string_equal(field, "packing");
    cs_design_file_destroy(&f);
}

typedef struct fab_strokes {
    int n;
    double box[4];
} fab_strokes;

static bool fab_count(void *ctx, const double *xy, int n)
{
    fab_strokes *s = ctx;
    ++s->n;
    for (int i = 0; i < n; ++i) {
        s->box[0] = fmin(s->box[0], xy[2 * i]), s->box[1] = fmin(s->box[1], xy[2 * i + 1]);
        s->box[2] = fmax(s->box[2], xy[2 * i]), s->box[3] = fmax(s->box[3], xy[2 * i + 1]);
    }
    return true;
}

static void fab_stroke_font(void **state)
{
    (void)state;
    const char *chars = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ-";
    for (const char *c = chars; *c; ++c) {
        cs_cut_label lb = {.at = {10, 20}, .angle_deg = 0, .height = 6};
        lb.text[0] = *c;
        fab_strokes s = {0, {INFINITY, INFINITY, -INFINITY, -INFINITY}};
        assert_true(csi_fab_stroke_text(&lb, fab_count, &s));
        if (s.n < 1) fail_msg("'%c' has no strokes", *c);
        /* inside the 4 x 6 cell centred on at (cap height 6) */
        assert_true(s.box[0] >= 8 - 1e-12 && s.box[2] <= 12 + 1e-12 && s.box[1] >= 17 - 1e-12 && s.box[3] <= 23 + 1e-12);
        if (*c != '-') assert_true(s.box[3] - s.box[1] > 5.99); /* full height */
    }
    /* turned by 90 degrees, "A12" is 14 units tall and 6 wide */
    cs_cut_label lb = {.text = "A12", .at = {0, 0}, .angle_deg = 90, .height = 6};
    fab_strokes s = {0, {INFINITY, INFINITY, -INFINITY, -INFINITY}};
    assert_true(csi_fab_stroke_text(&lb, fab_count, &s));
    assert_int_equal(s.n, 2 + 2 + 1);
    assert_true(fabs(s.box[3] - s.box[1] - 14) < 1e-9 && fabs(s.box[2] - s.box[0] - 6) < 1e-9);
    assert_true(fabs(csi_fab_stroke_width("A12", 6) - 14) < 1e-12);
}

static void fab_colours(void **state)
{
    (void)state;
    cs_cut_style s = cs_cut_style_default();
    assert_string_equal(s.cut, "#ff0000");
    assert_string_equal(s.engrave, "#0000ff");
    cs_error err;
    cs_error_clear(&err);
    assert_int_equal(cs_cut_style_parse_colors(&s, "engrave=#00FF00,score=#123456", &err), CS_OK);
    assert_string_equal(s.engrave, "#00ff00");
    assert_string_equal(s.score, "#123456");
    assert_string_equal(s.cut, "#ff0000");
    assert_int_equal(cs_cut_style_parse_colors(&s, "cut=#ff00", &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "'cut=#ff00': the colour must be #rrggbb"));
    assert_int_equal(cs_cut_style_parse_colors(&s, "cutt=#ff0000", &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "'cutt': unknown kind"));
    assert_int_equal(cs_cut_style_parse_colors(&s, "cut", &err), CS_ERR_INVALID);
    assert_string_equal(s.cut, "#ff0000");
    assert_int_equal(cs_cut_dxf_colour("#ff0000"), 1);
    assert_int_equal(cs_cut_dxf_colour("#0000ff"), 5);
    assert_int_equal(cs_cut_dxf_colour("#00a000"), 3);
    assert_int_equal(cs_cut_dxf_colour("#f0f0f0"), 7);
}

static void fab_flat_angle(void **state)
{
    (void)state;
    /* curved_lattice: a square grid of wavy curves; the ring: its own angles */
    cs_design_file *f;
    cs_cut_layout l;
    fab_build(fab_examples[0], NULL, &f, &l);
    double a = cs_cut_mean_opening_angle(&l) * 180 / CS_PI;
    print_message("    curved_lattice: mean flat opening angle %.6f deg\n", a);
    assert_true(fabs(a - 90) < 10); /* a square grid whose curves wave by about 10 degrees */
    cs_cut_free(&l);
    cs_design_file_destroy(&f);
}

/* A ring beam (family A: radius 50 mm through 12 nodes step_deg apart, closed or open, its
 * segments' offsets ring_offset (m)) crossed at every node by a radial beam (family B, 24 mm long,
 * straight), written as a design file and loaded. */
static cs_design_file *fab_ring_design(const char *name, double step_deg, bool closed, double ring_offset)
{
    char path[512];
    test_tmpdir_path(name, path, sizeof path);
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fprintf(fp, "{\"format\": \"cshell.design/1\", \"materials\": {\"p\": {\"E\": 1e9, \"nu\": 0.3}},"
                "\"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.008, \"height\": 0.002}},"
                "\"material\": \"p\", \"section\": \"s\", \"nodes\": [");
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 12; ++k) {
            double t = step_deg * k * CS_PI / 180, rad = 0.05 + 0.012 * (r == 0 ? 0 : r == 1 ? -1 : 1);
            fprintf(fp, "%s[%.17g, %.17g]", r + k ? ", " : "", rad * cos(t), rad * sin(t));
        }
    fprintf(fp, "], \"curves\": [[0,1,2,3,4,5,6,7,8,9,10,11%s]", closed ? ",0" : "");
    for (int k = 0; k < 12; ++k) fprintf(fp, ", [%d, %d, %d]", 12 + k, k, 24 + k);
    fprintf(fp, "], \"offsets\": [");
    int nring = closed ? 12 : 11;
    for (int k = 0; k < nring + 24; ++k) fprintf(fp, "%s[%.17g]", k ? ", " : "", k < nring ? ring_offset : 0.0);
    fprintf(fp, "]}\n");
    fclose(fp);
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_load(path, &err);
    if (!f) fail_msg("%s", err.message);
    return f;
}

/* Two ends of a closed ring beam that overlap: the closest approach names them. */
static void fab_near_ends(void **state)
{
    (void)state;
    /* an open ring beam of 353 degrees (ends 6.1 mm apart), straight segments */
    cs_design_file *f = fab_ring_design("seam.json", 353.0 / 11, false, 0);
    cs_error err;
    cs_error_clear(&err);
    cs_cut_source src = fab_source(f);
    cs_cut_layout l;
    assert_int_equal(cs_cut_build(&src, NULL, &l, &err), CS_OK);
    const cs_cut_beam *bm = &l.beams[0];
    print_message("    ring beam: ends %.6f mm apart (at %.3f and %.3f of %.3f mm), self-intersecting %d\n",
                  bm->near_distance, bm->near_s[0], bm->near_s[1], bm->length, bm->self_intersecting);
    /* chord of the 7 degree seam on a 50 mm circle: 6.105 mm; the ends are the closest points (the
     * centreline is sampled at 0.5 mm steps, but the spline between the nodes bends off the circle) */
    assert_true(fabs(bm->near_distance - 100 * sin(3.5 * CS_PI / 180)) < 0.3);
    assert_true(bm->near_s[0] < 0.5 && bm->near_s[1] > bm->length - 0.5);
    assert_true(bm->self_intersecting); /* 6 mm apart: the 8 mm wide ends overlap */
    assert_true(bm->min_radius > 4);     /* not the curvature */
    for (int64_t b = 1; b < l.nbeams; ++b) assert_false(l.beams[b].near_distance < 8);
    cs_cut_free(&l);
    cs_design_file_destroy(&f);
}

/* Distance from p to the polyline xy (n points). */
static double fab_polyline_distance(const double *xy, int64_t n, const double *p)
{
    double best = INFINITY;
    for (int64_t i = 0; i + 1 < n; ++i) best = fmin(best, sqrt(fab_point_seg2(p, xy + 2 * i, xy + 2 * i + 2)));
    return best;
}

/* A closed ring's flat beam: two loops, the outer counter-clockwise and the inner clockwise inside
 * it, every vertex at the half width h from the centreline (the offset moves h / cos(half the
 * turn) along the bisector: exactly h from both edges on the inner side of a bend, h / cos(half
 * the turn) from the vertex on the outer side, 2e-5 mm more here), widened around every joint (the
 * one at the ring's start too, on both sides of it), the area 2 h L (of the mitred offsets, to
 * rounding) and that of the annulus, π((R + h)^2 - (R - h)^2), around the near circle (1.8e-6
 * relative), holes and labels on it, and beams nested in its hole. */
static void fab_closed_ring(void **state)
{
    (void)state;
    for (int cw = 0; cw < 2; ++cw) {
        /* the ring's control points on the circle: its segments bulge out by the sagitta of 30
         * degrees (offsets to the right of a counter-clockwise ring are negative) */
        double sagitta = 0.05 * (1 - cos(CS_PI / 12));
        cs_design_file *f = fab_ring_design(cw ? "ring_cw.json" : "ring_ccw.json", cw ? -30 : 30, true, cw ? sagitta : -sagitta);
        cs_cut_source src = fab_source(f);
        cs_error err;
        cs_cut_layout l;
        cs_cut_def def = cs_cut_def_default();
        assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
        const cs_cut_beam *bm = &l.beams[0];
        assert_true(bm->closed && bm->ninner > 100 && bm->njoints == 12 && bm->nholes == 12);
        assert_false(bm->self_intersecting);
        for (int64_t b = 1; b < l.nbeams; ++b) assert_true(!l.beams[b].closed && l.beams[b].ninner == 0);
        /* the centreline on the sheet (to_sheet of the flat design's) */
        double *c = cs_malloc(sizeof(double) * 2 * (size_t)bm->ncenter);
        const double *t = bm->to_sheet;
        for (int64_t i = 0; i < bm->ncenter; ++i) {
            const double *p = bm->center + 2 * i;
            c[2 * i] = t[0] * p[0] + t[1] * p[1] + t[2], c[2 * i + 1] = t[3] * p[0] + t[4] * p[1] + t[5];
        }
        assert_true(hypot(c[0] - c[2 * bm->ncenter - 2], c[1] - c[2 * bm->ncenter - 1]) == 0); /* ends where it starts */
        /* the largest turn of the centreline at a vertex (around the ring) */
        double turn = 0;
        for (int64_t i = 0; i + 1 < bm->ncenter; ++i) {
            const double *p = c + 2 * (i > 0 ? i : bm->ncenter - 1), *a = p - 2, *q = c + 2 * (i + 1);
            turn = fmax(turn, fabs(atan2((p[0] - a[0]) * (q[1] - p[1]) - (p[1] - a[1]) * (q[0] - p[0]),
                                         (p[0] - a[0]) * (q[0] - p[0]) + (p[1] - a[1]) * (q[1] - p[1]))));
        }
        double h = 4, lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, area[2] = {0, 0};
        const double *loops[2] = {bm->outline, bm->inner};
        int64_t nl[2] = {bm->npoints, bm->ninner};
        for (int k = 0; k < 2; ++k) {
            for (int64_t i = 0; i < nl[k]; ++i) {
                const double *p = loops[k] + 2 * i, *q = loops[k] + 2 * ((i + 1) % nl[k]);
                double d = fab_polyline_distance(c, bm->ncenter, p) - h;
                lo[k] = fmin(lo[k], d), hi[k] = fmax(hi[k], d);
                area[k] += 0.5 * (p[0] * q[1] - q[0] * p[1]);
            }
        }
        for (int64_t i = 0; i < bm->ninner; ++i) assert_true(fab_inside(bm->outline, bm->npoints, bm->inner + 2 * i));
        for (int64_t i = 0; i < bm->npoints; i += 7) assert_false(fab_inside(bm->inner, bm->ninner, bm->outline + 2 * i));
        /* the centreline's mean radius about the design's centre (0, 0): the closed form of the annulus */
        double R = 0;
        for (int64_t i = 0; i + 1 < bm->ncenter; ++i) R += hypot(bm->center[2 * i], bm->center[2 * i + 1]);
        R /= (double)(bm->ncenter - 1);
        double ring = 2 * h * bm->length, rel = fabs(bm->area - ring) / ring;
        double annulus = CS_PI * ((R + h) * (R + h) - (R - h) * (R - h)), rel_annulus = fabs(bm->area - annulus) / annulus;
        double bound = h * (1 / cos(0.5 * turn) - 1);
        print_message("    closed ring (%s): %" PRId64 " + %" PRId64 " loop points; distance - h: outer [%.2e, %.2e] mm "
                      "(bound h (1/cos(turn/2) - 1) = %.2e at the largest turn %.4f rad), inner [%.2e, %.2e] mm; area %.4f "
                      "mm^2 vs 2 h L %.2e relative, vs pi((R+h)^2 - (R-h)^2) at the mean radius %.4f mm %.2e\n",
                      cw ? "clockwise" : "counter-clockwise", bm->npoints, bm->ninner, lo[0], hi[0], bound, turn, lo[1],
                      hi[1], bm->area, rel, R, rel_annulus);
        assert_true(lo[0] > -1e-9 && hi[0] <= bound * (1 + 1e-6) + 1e-9);
        assert_true(fabs(lo[1]) < 1e-9 && fabs(hi[1]) < 1e-9);
        assert_true(area[0] > 0 && area[1] < 0 && fabs(bm->area - (area[0] + area[1])) < 1e-9 * bm->area);
        assert_true(rel < 1e-12);
        assert_true(rel_annulus < 5e-6);
        /* and that of the design's circle, R = 50 mm: the spline through 24 points of it is 0.3 um inside */
        assert_true(fabs(bm->area - CS_PI * (54 * 54 - 46 * 46)) < 2e-5 * bm->area);
        /* holes on the centreline, in order along it, from s = 0 */
        for (int64_t j = 0; j < bm->njoints; ++j) {
            assert_true(fab_polyline_distance(c, bm->ncenter, bm->holes + 2 * j) < 1e-6);
            assert_true(fabs(bm->joint_s[j] - bm->length * (double)j / 12) < 0.5);
        }
        /* the name and the 12 joint IDs engraved inside the strip */
        assert_int_equal(bm->nlabels, 13);
        for (int64_t j = 0; j < bm->nlabels; ++j)
            assert_true(fab_polyline_distance(c, bm->ncenter, bm->labels[j].at) < 0.2);
        cs_free(c);
        /* nested on 120 x 120 mm beds (the 108 mm ring fits with its margins): radial beams (32 x 8
         * mm) in its 92 mm hole, the gap from its inner loop and from each other */
        cs_cut_free(&l);
        def.sheet_width = def.sheet_height = 120;
        assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
        double closest = fab_check_nested(&l, def.gap, "ring on 120 x 120");
        int64_t in_hole = 0;
        for (int64_t b = 1; b < l.nbeams; ++b) {
            const cs_cut_beam *o = &l.beams[b];
            if (o->sheet != l.beams[0].sheet) continue;
            for (int64_t i = 0; i < o->npoints; ++i) assert_true(fab_inside(l.beams[0].inner, l.beams[0].ninner, o->outline + 2 * i));
            ++in_hole;
        }
        print_message("    ring on 120 x 120 mm beds: %" PRId64 " sheets, %" PRId64 " radial beams in its hole, closest "
                      "outlines %.6f mm apart (gap %g)\n", l.nsheets, in_hole, closest, def.gap);
        assert_true(in_hole >= 8 && l.nsheets == 2);
        cs_cut_free(&l);
        /* widened by 2 mm around the joints: h = 5 at the joints, the first one (s = 0) on both sides */
        def = cs_cut_def_default();
        def.widen = 2;
        assert_int_equal(cs_cut_build(&src, &def, &l, &err), CS_OK);
        bm = &l.beams[0];
        assert_false(bm->self_intersecting);
        assert_true(fabs(bm->max_half_width - 5) < 1e-12);
        for (int k = 0; k < 2; ++k) {
            const double *lp = k ? bm->inner : bm->outline;
            int64_t n = k ? bm->ninner : bm->npoints;
            for (int64_t j = 0; j < bm->nholes; ++j) { /* the loops come within 5 mm of every hole centre */
                double d = INFINITY;
                for (int64_t i = 0; i < n; ++i)
                    d = fmin(d, hypot(lp[2 * i] - bm->holes[2 * j], lp[2 * i + 1] - bm->holes[2 * j + 1]));
                assert_true(fabs(d - 5) < 2e-3);
            }
        }
        cs_cut_free(&l);
        cs_design_file_destroy(&f);
    }
}

int test_fab_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fab_joint_ids),  cmocka_unit_test(fab_packing),    cmocka_unit_test(fab_nesting),    cmocka_unit_test(fab_stroke_font),
        cmocka_unit_test(fab_colours),    cmocka_unit_test(fab_flat_angle), cmocka_unit_test(fab_near_ends),
        cmocka_unit_test(fab_closed_ring),
    };
    return cmocka_run_group_tests_name("fab", tests, test_tmpdir_setup, test_tmpdir_teardown);
}
