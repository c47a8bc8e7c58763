/* Charts (cshell/plot.h): the tick choice, then PNGs read back with cairo and checked pixel by
 * pixel (a series' colour appears where its line runs), degenerate data and bad arguments. */
#include "test_util.h"
#include "test_tmpdir.h"

#include <cairo/cairo.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/plot.h"
#include "cshell/render.h"
#include "render/plot_internal.h"

/* ---------------------------------------------------------------------------------- */
/* Ticks */

static void check_major(const csi_plot_axis *a, const double *want, int n)
{
    assert_int_equal(a->nmajor, n);
    for (int k = 0; k < n; ++k)
        if (!(fabs(a->major[k] - want[k]) <= 1e-12)) fail_msg("tick %d: %.17g, want %.17g", k, a->major[k], want[k]);
    assert_true(a->lo <= a->major[0] && a->major[n - 1] <= a->hi);
}

static void check_label(const csi_plot_axis *a, double c, const char *want)
{
    char buf[48];
    csi_plot_tick_label(a, c, buf, sizeof buf);
    if (strcmp(buf, want)) fail_msg("label of %.17g: '%s', want '%s'", c, buf, want);
}

static void plot_linear_ticks_are_1_2_5_steps(void **state)
{
    (void)state;
    csi_plot_axis a;
    csi_plot_ticks(0, 1, false, &a);
    check_major(&a, (const double[]){0, 0.2, 0.4, 0.6, 0.8, 1}, 6);
    assert_true(a.lo == 0 && a.hi == 1 && a.nminor == 0);
    check_label(&a, a.major[1], "0.2");
    check_label(&a, a.major[3], "0.6");
    check_label(&a, a.major[5], "1");
    /* limits at round values outside the data: 1239 / 5 ≈ 248 -> steps of 200 */
    csi_plot_ticks(-5, 1234, false, &a);
    check_major(&a, (const double[]){-200, 0, 200, 400, 600, 800, 1000, 1200, 1400}, 9);
    check_label(&a, 800, "800");
    check_label(&a, 1400, "1400");
    csi_plot_ticks(0.5, 3.7, false, &a); /* 3.2 / 5 = 0.64 -> 0.5 */
    check_major(&a, (const double[]){0.5, 1, 1.5, 2, 2.5, 3, 3.5, 4}, 8);
    check_label(&a, 1.5, "1.5");
    csi_plot_ticks(2e6, 1.1e7, false, &a);
    check_major(&a, (const double[]){2e6, 4e6, 6e6, 8e6, 1e7, 1.2e7}, 6);
    check_label(&a, 1.2e7, "1.2e+07");
    csi_plot_ticks(-3e-5, 0, false, &a);
    assert_true(a.lo <= -3e-5 && a.hi == 0 && fabs(a.step - 5e-6) < 1e-20);
}

static void plot_log_ticks_are_decades(void **state)
{
    (void)state;
    csi_plot_axis a;
    csi_plot_ticks(0.0013, 870, true, &a);
    check_major(&a, (const double[]){-3, -2, -1, 0, 1, 2, 3}, 7);
    assert_true(a.lo == -3 && a.hi == 3 && a.step == 1);
    assert_int_equal(a.nminor, 6 * 8); /* 2..9 in each of 6 decades */
    assert_true(fabs(a.minor[0] - (-3 + log10(2))) < 1e-15 && fabs(a.minor[47] - (2 + log10(9))) < 1e-15);
    check_label(&a, -3, "0.001");
    check_label(&a, 0, "1");
    check_label(&a, 3, "1000");
    csi_plot_ticks(1e-7, 2e-6, true, &a);
    check_major(&a, (const double[]){-7, -6, -5}, 3);
    check_label(&a, -7, "1e-07");
    /* exact powers of ten are not pushed out by rounding; one power of ten gets a decade each side */
    csi_plot_ticks(0.001, 1000, true, &a);
    assert_true(a.lo == -3 && a.hi == 3);
    csi_plot_ticks(1, 1, true, &a);
    check_major(&a, (const double[]){-1, 0, 1}, 3);
    /* 600 decades: labelled every 100, minor ticks at the decades between */
    csi_plot_ticks(1e-300, 1e300, true, &a);
    check_major(&a, (const double[]){-300, -200, -100, 0, 100, 200, 300}, 7);
    assert_int_equal(a.nminor, CSI_PLOT_MAX_MINOR);
    check_label(&a, 100, "1e+100");
}

/* Degenerate ranges still give an axis: finite limits, lo < hi, at least two labelled ticks. */
static void plot_degenerate_ranges_give_an_axis(void **state)
{
    (void)state;
    const double cases[][3] = {
        {0.37, 0.37, 0}, {0, 0, 0}, {-4, -4, 0}, {1, 1 + 1e-15, 0}, {-DBL_MAX, DBL_MAX, 0},
        {DBL_MAX, DBL_MAX, 0}, {4.9e-324, 4.9e-324, 0}, {1, 0, 0}, {NAN, 1, 0}, {0, INFINITY, 0},
        {4.9e-324, DBL_MAX, 1}, {5, 5, 1}, {-1, 3, 1}, {NAN, NAN, 1}, {0, 0, 1},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        csi_plot_axis a;
        csi_plot_ticks(cases[i][0], cases[i][1], cases[i][2] != 0, &a);
        if (!(isfinite(a.lo) && isfinite(a.hi) && a.lo < a.hi && a.nmajor >= 2 && a.step > 0))
            fail_msg("case %zu [%g, %g]: axis [%g, %g], %d ticks", i, cases[i][0], cases[i][1], a.lo, a.hi, a.nmajor);
        for (int k = 1; k < a.nmajor; ++k) assert_true(a.major[k] > a.major[k - 1]);
        bool data = cases[i][0] <= cases[i][1] && isfinite(cases[i][0]) && isfinite(cases[i][1]) &&
                    (cases[i][2] == 0 || cases[i][0] > 0);
        double lo = cases[i][2] != 0 ? pow(10, a.lo) : a.lo, hi = cases[i][2] != 0 ? pow(10, a.hi) : a.hi;
        if (data && !(lo <= cases[i][0] && cases[i][1] <= hi) && cases[i][0] > DBL_MIN)
            fail_msg("case %zu: [%g, %g] does not cover the data", i, lo, hi);
    }
    csi_plot_axis a;
    csi_plot_ticks(NAN, NAN, false, &a);
    assert_true(a.lo == 0 && a.hi == 1);
    csi_plot_ticks(-1, -0.5, true, &a); /* nothing drawable on a log axis */
    assert_true(a.lo == 0 && a.hi == 1);
}

/* ---------------------------------------------------------------------------------- */
/* Pictures read back */

static const char *tmp_path(const char *name)
{
    static char path[128];
    test_tmpdir_path(name, path, sizeof path);
    return path;
}

/* Pixels of one colour in a PNG read back: count, mean position and bounding box. */
typedef struct color_hits {
    long count;
    double mean[2];
    int box[4]; /* x0, y0, x1, y1 */
} color_hits;

static cairo_surface_t *read_png(const char *path, int width, int height)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS)
        fail_msg("%s: %s", path, cairo_status_to_string(cairo_surface_status(s)));
    assert_int_equal(cairo_image_surface_get_width(s), width);
    assert_int_equal(cairo_image_surface_get_height(s), height);
    return s;
}

static uint32_t pixel(cairo_surface_t *s, int x, int y)
{
    const unsigned char *row = cairo_image_surface_get_data(s) + (size_t)y * cairo_image_surface_get_stride(s);
    return ((const uint32_t *)row)[x] & 0xffffff;
}

/* Pixels within 1/255 per channel of rgb (what cairo stores for a fully covered pixel). */
static color_hits find_color(cairo_surface_t *s, const double rgb[3])
{
    color_hits h = {0, {0, 0}, {INT32_MAX, INT32_MAX, -1, -1}};
    int w = cairo_image_surface_get_width(s), ht = cairo_image_surface_get_height(s);
    int want[3] = {(int)lround(rgb[0] * 255), (int)lround(rgb[1] * 255), (int)lround(rgb[2] * 255)};
    for (int y = 0; y < ht; ++y)
        for (int x = 0; x < w; ++x) {
            uint32_t p = pixel(s, x, y);
            int c[3] = {(int)(p >> 16) & 255, (int)(p >> 8) & 255, (int)p & 255};
            if (abs(c[0] - want[0]) > 1 || abs(c[1] - want[1]) > 1 || abs(c[2] - want[2]) > 1) continue;
            ++h.count;
            h.mean[0] += x;
            h.mean[1] += y;
            h.box[0] = x < h.box[0] ? x : h.box[0];
            h.box[1] = y < h.box[1] ? y : h.box[1];
            h.box[2] = x > h.box[2] ? x : h.box[2];
            h.box[3] = y > h.box[3] ? y : h.box[3];
        }
    if (h.count) h.mean[0] /= h.count, h.mean[1] /= h.count;
    return h;
}

static color_hits plot_and_find(const char *name, const cs_plot_series *s, int n, const cs_plot_def *def,
                                const double rgb[3])
{
    cs_error err;
    cs_error_clear(&err);
    cs_plot_def d = def ? *def : cs_plot_def_default();
    if (cs_plot_png(tmp_path(name), s, n, &d, &err) != CS_OK) fail_msg("%s: %s", name, err.message);
    cairo_surface_t *png = read_png(tmp_path(name), d.width, d.height);
    color_hits h = find_color(png, rgb);
    cairo_surface_destroy(png);
    return h;
}

static const double rising_rgb[3] = {0.8, 0, 0.8}, falling_rgb[3] = {0, 0.6, 0.5};

/* y = x over 11 points (markers) and y = 10 - x over 101 points (a plain line): each colour is
 * where its line runs, rising or falling across the plot area, and nowhere else. */
static void plot_series_are_drawn_in_their_colours(void **state)
{
    (void)state;
    double x[101], up[101], down[101];
    for (int k = 0; k <= 100; ++k) x[k] = 0.1 * k, down[k] = 10 - x[k];
    for (int k = 0; k <= 10; ++k) up[k] = k;
    cs_plot_series s[2] = {{NULL, 11, up, up, {rising_rgb[0], rising_rgb[1], rising_rgb[2]}, false},
                           {NULL, 101, x, down, {falling_rgb[0], falling_rgb[1], falling_rgb[2]}, false}};
    cs_plot_def def = cs_plot_def_default();
    def.title = "two lines";
    def.xlabel = "iteration";
    def.ylabel = "value";
    color_hits r = plot_and_find("two.png", s, 2, &def, rising_rgb), f = plot_and_find("two.png", s, 2, &def, falling_rgb);
    printf("    rising: %ld pixels in [%d, %d] x [%d, %d]; falling: %ld pixels in [%d, %d] x [%d, %d]\n", r.count,
           r.box[0], r.box[2], r.box[1], r.box[3], f.count, f.box[0], f.box[2], f.box[1], f.box[3]);
    /* 2 px lines across ~900 x 500 px (~1000 px long): the falling one has ~850 fully covered
     * pixels, the rising one its markers too */
    assert_true(r.count > 1000 && f.count > 700);
    for (int i = 0; i < 2; ++i) {
        const color_hits *h = i ? &f : &r;
        assert_true(h->box[0] < 0.15 * def.width && h->box[2] > 0.85 * def.width);
        assert_true(h->box[1] < 0.2 * def.height && h->box[3] > 0.7 * def.height);
        assert_true(fabs(h->mean[0] - 0.5 * (h->box[0] + h->box[2])) < 30);
    }
    /* pixel rows grow downwards: the rising line's left end is at the bottom */
    cairo_surface_t *png = read_png(tmp_path("two.png"), def.width, def.height);
    color_hits left_r = {0, {0, 0}, {0, 0, 0, 0}}, left_f = left_r;
    for (int y = 0; y < def.height; ++y)
        for (int xp = r.box[0]; xp < r.box[0] + 40; ++xp) {
            uint32_t p = pixel(png, xp, y);
            if (p == 0xcc00cc) left_r.count++, left_r.mean[1] += y;
            if (p == 0x009980) left_f.count++, left_f.mean[1] += y;
        }
    cairo_surface_destroy(png);
    assert_true(left_r.count > 0 && left_f.count > 0);
    assert_true(left_r.mean[1] / left_r.count > 0.6 * def.height && left_f.mean[1] / left_f.count < 0.4 * def.height);
    /* without the falling series its colour is gone */
    color_hits none = plot_and_find("one.png", s, 1, &def, falling_rgb);
    assert_int_equal(none.count, 0);
    /* labelled, each series has a legend entry in its colour below the plot area */
    s[0].label = "rising", s[1].label = "falling";
    color_hits lr = plot_and_find("legend.png", s, 2, &def, rising_rgb), lf = plot_and_find("legend.png", s, 2, &def, falling_rgb);
    printf("    with the legend: %ld and %ld pixels, lowest at rows %d and %d\n", lr.count, lf.count, lr.box[3], lf.box[3]);
    assert_true(lr.count > r.count + 30 && lf.count > f.count + 30);
    assert_true(lr.box[3] > r.box[3] + 10 && lf.box[3] > f.box[3] + 10);
    s[0].label = s[1].label = NULL;
    /* markers on the 11-point series: the same line with 51 points (no markers) has fewer pixels */
    double fine[51];
    for (int k = 0; k <= 50; ++k) fine[k] = 0.2 * k;
    cs_plot_series plain = {NULL, 51, fine, fine, {rising_rgb[0], rising_rgb[1], rising_rgb[2]}, false};
    color_hits with = plot_and_find("marked.png", s, 1, &def, rising_rgb);
    color_hits without = plot_and_find("plain.png", &plain, 1, &def, rising_rgb);
    printf("    11 points with markers: %ld pixels; 51 points without: %ld\n", with.count, without.count);
    assert_true(with.count > without.count + 11 * 15);
}

/* An automatic colour is the colour map's start for a single series, its two ends for two. */
static void plot_automatic_colours_come_from_the_colour_map(void **state)
{
    (void)state;
    const double x[3] = {1, 2, 3}, y[3] = {1, 4, 2};
    cs_plot_series s[2] = {{"a", 3, x, y, {-1, -1, -1}, false}, {"b", 3, x, x, {-1, -1, -1}, false}};
    double lo[3], hi[3];
    cs_render_colormap(0, lo);
    cs_render_colormap(1, hi);
    assert_true(plot_and_find("auto1.png", s, 1, NULL, lo).count > 200);
    assert_int_equal(plot_and_find("auto1.png", s, 1, NULL, hi).count, 0);
    assert_true(plot_and_find("auto2.png", s, 2, NULL, lo).count > 200);
    assert_true(plot_and_find("auto2.png", s, 2, NULL, hi).count > 200);
}

/* Data that leaves little or nothing to draw still makes a PNG of the asked size (the series
 * have no labels: a legend entry would show their colour). */
static void plot_degenerate_data_writes_a_png(void **state)
{
    (void)state;
    const double c[3] = {0.8, 0, 0.8};
    const double one_x = 3, one_y = 2.5;
    const double xs[6] = {0, 1, 2, 3, 4, 5}, flat[6] = {7, 7, 7, 7, 7, 7}, negative[6] = {0, -1, -2, -3, -4, -5};
    const double holes[6] = {NAN, 1, INFINITY, 3, -INFINITY, NAN}, bad_x[6] = {NAN, 1, 2, INFINITY, 4, 5};
    const double huge[6] = {-DBL_MAX, DBL_MAX, 0, DBL_MAX, -DBL_MAX, 1e-300};
    cs_plot_series one = {NULL, 1, &one_x, &one_y, {c[0], c[1], c[2]}, false};
    cs_plot_series same = {NULL, 6, xs, flat, {c[0], c[1], c[2]}, false};
    cs_plot_series empty = {NULL, 0, NULL, NULL, {-1, -1, -1}, false};
    cs_plot_series nonpos = {NULL, 6, xs, negative, {c[0], c[1], c[2]}, false};
    cs_plot_series gaps = {NULL, 6, xs, holes, {c[0], c[1], c[2]}, false};
    cs_plot_series gaps_x = {NULL, 6, bad_x, xs, {c[0], c[1], c[2]}, false};
    cs_plot_series extreme = {NULL, 6, xs, huge, {c[0], c[1], c[2]}, false};
    cs_plot_def lin = cs_plot_def_default(), logy = lin;
    logy.log_y = true;
    /* a point alone (and the isolated points between the gaps) shows as a marker or dot */
    assert_true(plot_and_find("one.png", &one, 1, &lin, c).count > 20);
    assert_true(plot_and_find("one_log.png", &one, 1, &logy, c).count > 20);
    assert_true(plot_and_find("same.png", &same, 1, &lin, c).count > 500);
    assert_true(plot_and_find("same_log.png", &same, 1, &logy, c).count > 500);
    assert_int_equal(plot_and_find("empty.png", &empty, 1, &lin, c).count, 0);
    assert_int_equal(plot_and_find("none.png", NULL, 0, &lin, c).count, 0);
    assert_int_equal(plot_and_find("nonpos_log.png", &nonpos, 1, &logy, c).count, 0);
    assert_true(plot_and_find("nonpos.png", &nonpos, 1, &lin, c).count > 500);
    assert_true(plot_and_find("gaps.png", &gaps, 1, &lin, c).count > 40);
    assert_true(plot_and_find("gaps_log.png", &gaps, 1, &logy, c).count > 40);
    assert_true(plot_and_find("gaps_x.png", &gaps_x, 1, &lin, c).count > 100);
    assert_true(plot_and_find("extreme.png", &extreme, 1, &lin, c).count > 100);
    assert_true(plot_and_find("extreme_log.png", &extreme, 1, &logy, c).count > 20);
    /* the smallest picture, crowded with text */
    cs_plot_def tiny = lin;
    tiny.width = tiny.height = 100;
    tiny.title = "a title much longer than the picture is wide";
    tiny.xlabel = tiny.ylabel = "a long axis label";
    cs_plot_series all[3] = {same, one, extreme};
    all[0].label = "all equal", all[1].label = "one point", all[2].label = "extreme";
    plot_and_find("tiny.png", all, 3, &tiny, c);
}

static void expect_invalid(const char *path, const cs_plot_series *s, int n, const cs_plot_def *def,
                           const char *want)
{
    cs_error err;
    cs_error_clear(&err);
    assert_int_equal(cs_plot_png(path, s, n, def, &err), CS_ERR_INVALID);
    assert_int_equal(err.status, CS_ERR_INVALID);
    if (!strstr(err.message, want) || strchr(err.message, '\n'))
        fail_msg("message '%s' does not say '%s' on one line", err.message, want);
    assert_int_equal(cs_plot_png(path, s, n, def, NULL), CS_ERR_INVALID);
}

static void plot_bad_arguments_are_invalid(void **state)
{
    (void)state;
    const double x[2] = {0, 1};
    cs_plot_series ok = {"s", 2, x, x, {0, 0, 1}, false};
    cs_plot_def def = cs_plot_def_default();
    int before = test_tmpdir_count(".png");
    const char *path = tmp_path("bad.png");
    expect_invalid(NULL, &ok, 1, &def, "no output path");
    expect_invalid(path, &ok, -1, &def, "-1 series");
    expect_invalid(path, NULL, 1, &def, "no series");
    cs_plot_series s = ok;
    s.count = -3;
    expect_invalid(path, &s, 1, &def, "series 0 has a negative count");
    s = ok;
    s.x = NULL;
    cs_plot_series two[2] = {ok, s};
    expect_invalid(path, two, 2, &def, "series 1 has no x values");
    s = ok;
    s.y = NULL;
    expect_invalid(path, &s, 1, &def, "series 0 has no y values");
    s = ok;
    s.color[1] = 1.5;
    expect_invalid(path, &s, 1, &def, "colour");
    s.color[1] = NAN;
    expect_invalid(path, &s, 1, &def, "colour");
    s.color[0] = -1, s.color[1] = 0.5, s.color[2] = -1;
    expect_invalid(path, &s, 1, &def, "colour");
    const int sizes[4][2] = {{99, 600}, {1000, 99}, {10001, 600}, {1000, 10001}};
    for (int k = 0; k < 4; ++k) {
        cs_plot_def d = def;
        d.width = sizes[k][0], d.height = sizes[k][1];
        expect_invalid(path, &ok, 1, &d, "outside 100..10000");
    }
    assert_int_equal(test_tmpdir_count(".png"), before);
    /* the edges of the size range are fine; a directory that is not there is an I/O error */
    def.width = 10000, def.height = 100;
    cs_error err;
    assert_int_equal(cs_plot_png(path, &ok, 1, &def, &err), CS_OK);
    assert_int_equal(cs_plot_png("/nonexistent-dir/plot.png", &ok, 1, NULL, &err), CS_ERR_IO);
    assert_int_equal(test_tmpdir_count(".png"), before + 1);
}

/* Stacked panels: each panel's series is drawn in its own band of the picture (top to bottom); a
 * points-only series is rings at its points and no line between them. */
static void plot_panels_stack_and_points_only_have_no_line(void **state)
{
    (void)state;
    const double x[3] = {0, 1, 2}, y[3] = {0, 1, 0}, flagged[3] = {NAN, 1, NAN};
    static const double rgb[3][3] = {{0.8, 0, 0.8}, {0, 0.6, 0.5}, {0.9, 0.5, 0}}, ring_rgb[3] = {0.1, 0.2, 0.9};
    cs_plot_series s[3][2];
    cs_plot_panel panels[3];
    for (int p = 0; p < 3; ++p) {
        s[p][0] = (cs_plot_series){NULL, 3, x, y, {rgb[p][0], rgb[p][1], rgb[p][2]}, false};
        s[p][1] = (cs_plot_series){NULL, 3, x, flagged, {ring_rgb[0], ring_rgb[1], ring_rgb[2]}, p == 0};
        panels[p] = (cs_plot_panel){s[p], p == 0 ? 2 : 1, cs_plot_def_default()};
    }
    cs_error err;
    cs_error_clear(&err);
    const int W = 600, H = 900;
    if (cs_plot_panels_png(tmp_path("panels.png"), panels, 3, W, H, &err) != CS_OK) fail_msg("%s", err.message);
    cairo_surface_t *png = read_png(tmp_path("panels.png"), W, H);
    for (int p = 0; p < 3; ++p) {
        color_hits h = find_color(png, rgb[p]);
        printf("    panel %d: %ld pixels in rows [%d, %d]\n", p, h.count, h.box[1], h.box[3]);
        assert_true(h.count > 300);
        assert_true(h.box[1] >= p * H / 3 && h.box[3] < (p + 1) * H / 3);
    }
    /* the ring series: pixels only near its one drawable point (x = 1, the peak), none along a line */
    color_hits r = find_color(png, ring_rgb);
    printf("    ring: %ld pixels in [%d, %d] x [%d, %d]\n", r.count, r.box[0], r.box[2], r.box[1], r.box[3]);
    assert_true(r.count > 20);
    assert_true(r.box[2] - r.box[0] <= 20 && r.box[3] - r.box[1] <= 20);
    cairo_surface_destroy(png);
    /* the same series as a line (points_only false) runs between its drawable points: with one
     * drawable point it is a dot, smaller than the ring */
    s[0][1].points_only = false;
    assert_int_equal(cs_plot_panels_png(tmp_path("panels.png"), panels, 3, W, H, &err), CS_OK);
    png = read_png(tmp_path("panels.png"), W, H);
    color_hits dot = find_color(png, ring_rgb);
    cairo_surface_destroy(png);
    assert_true(dot.count > 0 && dot.box[2] - dot.box[0] < r.box[2] - r.box[0]);
    /* too little height per panel, or none */
    assert_int_equal(cs_plot_panels_png(tmp_path("panels.png"), panels, 3, W, 250, &err), CS_ERR_INVALID);
    assert_int_equal(cs_plot_panels_png(tmp_path("panels.png"), panels, 0, W, H, &err), CS_ERR_INVALID);
}

/* ---------------------------------------------------------------------------------- */
/* Pictures with depth cues (cshell/render.h) */

static double brightness(uint32_t p) { return ((p >> 16) & 255) + ((p >> 8) & 255) + (p & 255); }

static void render_to(const char *name, const cs_render_scene *sc, const cs_render_def *def)
{
    cs_error err;
    cs_error_clear(&err);
    if (cs_render_polylines_png(tmp_path(name), sc, def, &err) != CS_OK) fail_msg("%s: %s", name, err.message);
}

/* A straight tube seen from above (horizontal in the picture): across it, the middle is brighter
 * than both edges (the diffuse light on a cylinder lit mostly from the viewer). */
static void render_tube_is_darker_at_its_edges(void **state)
{
    (void)state;
    const double pts[6] = {-1, 0, 0, 1, 0, 0};
    cs_render_polyline pl = {2, pts, NULL, {0.2, 0.8, 0.4}, 0, NULL, 0.2};
    cs_render_scene sc = {"tube", NULL, 1, &pl, 0, NULL, NULL, 1, 0, 0, false};
    cs_render_def def = cs_render_def_default();
    def.azimuth_deg = -90, def.elevation_deg = 90;
    render_to("tube.png", &sc, &def);
    cairo_surface_t *png = read_png(tmp_path("tube.png"), def.width, def.height);
    int x = def.width / 2, y0 = -1, y1 = -1;
    for (int y = 0; y < def.height; ++y)
        if (pixel(png, x, y) != 0xffffff) y1 = y, y0 = y0 < 0 ? y : y0;
    assert_true(y0 > 0 && y1 > y0);
    /* 0.2 m over a 2 m span fitted to ~1100 px: about 110 px across */
    printf("    tube rows [%d, %d]: edges %.0f and %.0f, middle %.0f (sum of RGB)\n", y0, y1,
           brightness(pixel(png, x, y0 + 2)), brightness(pixel(png, x, y1 - 2)),
           brightness(pixel(png, x, (y0 + y1) / 2)));
    assert_true(y1 - y0 > 80 && y1 - y0 < 140);
    double mid = 0;
    for (int y = y0; y <= y1; ++y) mid = fmax(mid, brightness(pixel(png, x, y)));
    assert_true(brightness(pixel(png, x, (y0 + y1) / 2)) > 1.5 * brightness(pixel(png, x, y1 - 2)));
    assert_true(brightness(pixel(png, x, (y0 + y1) / 2)) > 1.3 * brightness(pixel(png, x, y0 + 2)));
    assert_true(mid > 1.3 * brightness(pixel(png, x, y0 + 2)) && mid > 1.5 * brightness(pixel(png, x, y1 - 2)));
    cairo_surface_destroy(png);
    /* the same polyline without a tube width is a thin line */
    pl.tube_width = 0;
    render_to("tube.png", &sc, &def);
    png = read_png(tmp_path("tube.png"), def.width, def.height);
    int n = 0;
    for (int y = 0; y < def.height; ++y) n += pixel(png, x, y) != 0xffffff;
    cairo_surface_destroy(png);
    assert_true(n <= 5);
}

/* Two crossing tubes seen from above, the upper one (z = 1, nearer) given first: it is drawn last
 * (back to front by depth, not in the given order), so the crossing shows its colour; the lower
 * (farther) one is darker than where the nearer one's colour would put it. */
static void render_tubes_are_drawn_back_to_front(void **state)
{
    (void)state;
    const double upper[6] = {0, -1, 1, 0, 1, 1}, lower[6] = {-1, 0, 0, 1, 0, 0};
    cs_render_polyline pl[2] = {{2, upper, NULL, {0.1, 0.2, 0.9}, 0, NULL, 0.2},
                                {2, lower, NULL, {0.9, 0.2, 0.1}, 0, NULL, 0.2}};
    cs_render_scene sc = {NULL, NULL, 2, pl, 0, NULL, NULL, 1, 0, 0, false};
    cs_render_def def = cs_render_def_default();
    def.azimuth_deg = -90, def.elevation_deg = 90;
    render_to("cross.png", &sc, &def);
    cairo_surface_t *png = read_png(tmp_path("cross.png"), def.width, def.height);
    /* the lower tube's row, from a column on it away from the crossing, and the upper tube's
     * column, from a row on it: the crossing is where they meet */
    int px = 0, py = 0, found = 0;
    for (int y = 0; y < def.height; ++y)
        if (pixel(png, def.width / 2 + 150, y) != 0xffffff) py += y, ++found;
    assert_true(found > 0);
    py /= found, found = 0;
    for (int x = 0; x < def.width; ++x)
        if (pixel(png, x, py - 150) != 0xffffff) px += x, ++found;
    assert_true(found > 0);
    px /= found;
    uint32_t c = pixel(png, px, py);
    printf("    crossing at (%d, %d): RGB %06x\n", px, py, c);
    assert_true((c & 255) > 2 * ((c >> 16) & 255)); /* blue, the upper tube */
    /* the far tube darker: the two tubes' middles, away from the crossing (edge pixels blend with
     * the white background) */
    double far = (pixel(png, def.width / 2 + 150, py) >> 16) & 255, near = pixel(png, px, py - 150) & 255;
    printf("    red of the far tube %.0f, blue of the near one %.0f (middles)\n", far, near);
    /* 0.9 of full colour times the lit middle (0.92 at most): 211 near, 55 % of that far */
    assert_true(near > 180 && far < 0.65 * near && far > 0.45 * near);
    cairo_surface_destroy(png);
}

/* The three-view sheet: the scene drawn in the upper left (top), upper right (isometric) and lower
 * left (front) quarters of the plot area, nothing in the lower right but the scale bar. */
static void render_three_views_fill_three_panes(void **state)
{
    (void)state;
    const double pts[9] = {-1, -1, 0, 0, 0, 0.5, 1, 1, 0};
    cs_render_polyline pl = {3, pts, NULL, {0.1, 0.7, 0.3}, 0, NULL, 0.1};
    cs_render_scene sc = {"sheet", NULL, 1, &pl, 0, NULL, NULL, 1, 0, 0, true};
    cs_render_def def = cs_render_def_default();
    def.views = 3;
    render_to("sheet.png", &sc, &def);
    cairo_surface_t *png = read_png(tmp_path("sheet.png"), def.width, def.height);
    long quarter[4] = {0, 0, 0, 0};
    for (int y = 0; y < def.height; ++y)
        for (int x = 0; x < def.width; ++x) {
            uint32_t p = pixel(png, x, y);
            int r = (p >> 16) & 255, g = (p >> 8) & 255, b = p & 255;
            if (g > r + 30 && g > b + 30) ++quarter[(y > def.height / 2) * 2 + (x > def.width / 2)];
        }
    cairo_surface_destroy(png);
    printf("    green pixels per quarter: %ld %ld / %ld %ld\n", quarter[0], quarter[1], quarter[2], quarter[3]);
    assert_true(quarter[0] > 1000 && quarter[1] > 1000 && quarter[2] > 1000 && quarter[3] == 0);
    def.views = 2;
    cs_error err;
    assert_int_equal(cs_render_polylines_png(tmp_path("sheet.png"), &sc, &def, &err), CS_ERR_INVALID);
}

/* A point marker: a ring at the point and its text beside it (the text adds dark pixels, the ring
 * some around the point), and no legend entry: the picture with a point marker without text
 * differs from the plain one only by the ring. */
static void render_point_marker_is_labelled(void **state)
{
    (void)state;
    const double pts[6] = {0, 0, 0, 1, 0, 0};
    cs_render_polyline pl = {2, pts, NULL, {0.1, 0.7, 0.3}, 0, NULL, 0};
    cs_render_marker mk = {CS_RENDER_MARKER_POINT, {1, 0, 0}, {0, 0, 0}, "largest displacement 12.5 mm"};
    cs_render_scene sc = {"point", NULL, 1, &pl, 1, &mk, NULL, 1, 0, 0, false};
    cs_render_def def = cs_render_def_default();
    long dark[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
        sc.nmarkers = k < 2, mk.text = k == 0 ? "largest displacement 12.5 mm" : NULL;
        render_to("point.png", &sc, &def);
        cairo_surface_t *png = read_png(tmp_path("point.png"), def.width, def.height);
        for (int y = 0; y < def.height; ++y)
            for (int x = 0; x < def.width; ++x) {
                uint32_t p = pixel(png, x, y);
                dark[k] += ((p >> 16) & 255) < 128 && ((p >> 8) & 255) < 128 && (p & 255) < 128;
            }
        cairo_surface_destroy(png);
    }
    printf("    dark pixels: labelled point %ld, ring only %ld, none %ld\n", dark[0], dark[1], dark[2]);
    assert_true(dark[0] > dark[1] + 300);             /* the text */
    assert_true(dark[1] > dark[2] + 30 && dark[1] < dark[2] + 400); /* a ring, no legend entry */
}

int test_plot_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(plot_linear_ticks_are_1_2_5_steps),
        cmocka_unit_test(plot_log_ticks_are_decades),
        cmocka_unit_test(plot_degenerate_ranges_give_an_axis),
        cmocka_unit_test(plot_series_are_drawn_in_their_colours),
        cmocka_unit_test(plot_automatic_colours_come_from_the_colour_map),
        cmocka_unit_test(plot_degenerate_data_writes_a_png),
        cmocka_unit_test(plot_bad_arguments_are_invalid),
        cmocka_unit_test(plot_panels_stack_and_points_only_have_no_line),
        cmocka_unit_test(render_tube_is_darker_at_its_edges),
        cmocka_unit_test(render_tubes_are_drawn_back_to_front),
        cmocka_unit_test(render_three_views_fill_three_panes),
        cmocka_unit_test(render_point_marker_is_labelled),
    };
    return cmocka_run_group_tests_name("plot", tests, test_tmpdir_setup, test_tmpdir_teardown);
}
