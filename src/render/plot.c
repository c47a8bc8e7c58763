/* Charts of series y(x) with cairo (see include/cshell/plot.h). */
#include "cshell/plot.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/render.h"
#include "render/plot_internal.h"
#include "render/render_internal.h"

enum {
    MARGIN = 20,        /* blank border (px) */
    TITLE_PX = 18,      /* title font size */
    TEXT_PX = 13,       /* tick labels, axis labels, legend */
    MAJOR_TICK = 6,     /* tick mark lengths (px) */
    MINOR_TICK = 3,
    LEGEND_ROW = 20,    /* legend line height (px) */
    LEGEND_SAMPLE = 28, /* length of the line shown for a series in the legend (px) */
    MARKER_POINTS = 50  /* series with at most this many points get markers */
};

static const double grid_rgb[3] = {0.88, 0.88, 0.88};
static const double LINE_WIDTH = 2, MARKER_RADIUS = 3.5;

cs_plot_def cs_plot_def_default(void)
{
    cs_plot_def d;
    memset(&d, 0, sizeof d);
    d.width = 1000;
    d.height = 600;
    return d;
}

/* ---------------------------------------------------------------------------------- */
/* Ticks */

/* The axis limits as 1-2-5 multiples of the step around [lo, hi] (lo < hi, finite). */
static void linear_ticks(double lo, double hi, csi_plot_axis *a)
{
    /* below ~1e-12 relative the values cannot be labelled apart: one value */
    if (!(hi - lo > 1e-12 * fmax(fabs(lo), fabs(hi)))) {
        double mid = 0.5 * lo + 0.5 * hi, d = mid == 0 ? 1 : fmax(fabs(mid) * 0.1, DBL_MIN);
        lo = fmax(mid - d, -DBL_MAX);
        hi = fmin(mid + d, DBL_MAX);
    }
    double span = hi - lo;
    /* a span beyond DBL_MAX: its half, over half as many ticks */
    double step = isfinite(span) ? csi_render_nice_step(span, 5) : csi_render_nice_step(0.5 * hi - 0.5 * lo, 2);
    double k0 = floor(lo / step + 1e-9), k1 = ceil(hi / step - 1e-9);
    a->step = step;
    /* (k0 step may round to just inside lo) */
    a->lo = fmax(fmin(k0 * step, lo), -DBL_MAX);
    a->hi = fmin(fmax(k1 * step, hi), DBL_MAX);
    a->nmajor = 0;
    for (double k = k0; k <= k1 && a->nmajor < CSI_PLOT_MAX_MAJOR; ++k) {
        double c = fmin(fmax(k * step, a->lo), a->hi);
        if (fabs(c) < 1e-9 * step) c = 0;
        if (a->nmajor > 0 && !(c > a->major[a->nmajor - 1])) continue;
        a->major[a->nmajor++] = c;
    }
}

/* Decades from floor(log10 lo) to ceil(log10 hi), labelled every 1, 2, 5, 10... decades. */
static void log_ticks(double lo, double hi, csi_plot_axis *a)
{
    double e0 = floor(log10(lo) + 1e-9), e1 = ceil(log10(hi) - 1e-9);
    if (!(e1 > e0)) { /* one power of ten: the decades on either side */
        e0 -= 1;
        e1 += 1;
    }
    double n = e1 - e0, m = n <= 10 ? 1 : csi_render_nice_step(n, 5);
    e0 = floor(e0 / m) * m;
    e1 = ceil(e1 / m) * m;
    a->step = m;
    a->lo = e0;
    a->hi = e1;
    a->nmajor = 0;
    for (double e = e0; e <= e1 && a->nmajor < CSI_PLOT_MAX_MAJOR; e += m) a->major[a->nmajor++] = e;
    a->nminor = 0;
    if (m == 1) {
        for (double e = e0; e < e1; ++e)
            for (int j = 2; j <= 9 && a->nminor < CSI_PLOT_MAX_MINOR; ++j) a->minor[a->nminor++] = e + log10(j);
    } else {
        for (double e = e0; e < e1 && a->nminor < CSI_PLOT_MAX_MINOR; ++e)
            if (fmod(e - e0, m) != 0) a->minor[a->nminor++] = e;
    }
}

void csi_plot_ticks(double lo, double hi, bool log_axis, csi_plot_axis *axis)
{
    memset(axis, 0, sizeof *axis);
    axis->log = log_axis;
    bool data = lo <= hi && isfinite(lo) && isfinite(hi) && (!log_axis || lo > 0);
    if (log_axis)
        log_ticks(data ? lo : 1, data ? hi : 10, axis);
    else
        linear_ticks(data ? lo : 0, data ? hi : 1, axis);
}

void csi_plot_tick_label(const csi_plot_axis *axis, double c, char *buf, size_t size)
{
    if (axis->log) {
        if (c >= -3 && c <= 4)
            snprintf(buf, size, "%g", pow(10, c));
        else
            snprintf(buf, size, "1e%+03d", (int)c);
        return;
    }
    if (c == 0) {
        snprintf(buf, size, "0");
        return;
    }
    /* enough significant digits to tell ticks one step apart at the largest magnitude; fixed
     * notation for magnitudes 1e-4 .. 1e6, like %g */
    int big = (int)floor(log10(fmax(fabs(axis->lo), fabs(axis->hi))));
    int p = (int)floor(log10(axis->step) + 1e-9);
    int prec = big - p + 1;
    if (big >= -4 && big < 6 && prec < big + 1) prec = big + 1;
    prec = prec < 1 ? 1 : prec > 17 ? 17 : prec;
    snprintf(buf, size, "%.*g", prec, c);
}

/* ---------------------------------------------------------------------------------- */
/* Layout and drawing */

typedef struct chart {
    const cs_plot_series *series;
    int nseries;
    const cs_plot_def *def;
    csi_plot_axis x, y;
    double rect[4]; /* plot area x0, y0, x1, y1 (px) */
} chart;

static bool point_drawable(const cs_plot_def *def, double x, double y)
{
    return isfinite(x) && isfinite(y) && (!def->log_y || y > 0);
}

/* Axis coordinate to pixel: c runs from axis lo at p0 to hi at p1 (halves keep hi - lo finite). */
static double axis_pixel(const csi_plot_axis *a, double c, double p0, double p1)
{
    return p0 + (0.5 * c - 0.5 * a->lo) / (0.5 * a->hi - 0.5 * a->lo) * (p1 - p0);
}

static void point_pixel(const chart *ch, double x, double y, double px[2])
{
    px[0] = axis_pixel(&ch->x, x, ch->rect[0], ch->rect[2]);
    px[1] = axis_pixel(&ch->y, ch->def->log_y ? log10(y) : y, ch->rect[3], ch->rect[1]);
}

static void chart_axes(chart *ch)
{
    double box[4] = {INFINITY, INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < ch->nseries; ++i) {
        const cs_plot_series *s = &ch->series[i];
        for (int64_t k = 0; k < s->count; ++k) {
            if (!point_drawable(ch->def, s->x[k], s->y[k])) continue;
            box[0] = fmin(box[0], s->x[k]);
            box[1] = fmin(box[1], s->y[k]);
            box[2] = fmax(box[2], s->x[k]);
            box[3] = fmax(box[3], s->y[k]);
        }
    }
    csi_plot_ticks(box[0], box[2], false, &ch->x);
    csi_plot_ticks(box[1], box[3], ch->def->log_y, &ch->y);
}

static bool automatic_color(const cs_plot_series *s) { return s->color[0] < 0 && s->color[1] < 0 && s->color[2] < 0; }

/* Colour of series i: its own, or the colour map at evenly spread points for the automatic ones. */
static void series_color(const chart *ch, int i, double rgb[3])
{
    if (!automatic_color(&ch->series[i])) {
        memcpy(rgb, ch->series[i].color, 3 * sizeof(double));
        return;
    }
    int before = 0, total = 0;
    for (int j = 0; j < ch->nseries; ++j)
        if (automatic_color(&ch->series[j])) {
            before += j < i;
            ++total;
        }
    cs_render_colormap(total > 1 ? (double)before / (total - 1) : 0, rgb);
}

static bool has_markers(const cs_plot_series *s) { return s->points_only || s->count <= MARKER_POINTS; }

/* A filled dot, or for a points-only series a ring twice as large (visible around a line's dot). */
static void draw_marker(cairo_t *cr, const cs_plot_series *s, const double p[2])
{
    cairo_new_sub_path(cr);
    if (s->points_only) {
        cairo_set_line_width(cr, LINE_WIDTH);
        cairo_arc(cr, p[0], p[1], 2 * MARKER_RADIUS, 0, 2 * CS_PI);
        cairo_stroke(cr);
        return;
    }
    cairo_arc(cr, p[0], p[1], MARKER_RADIUS, 0, 2 * CS_PI);
    cairo_fill(cr);
}

/* The line through the drawable points, broken where one is not; a point alone is a dot. */
static void draw_series(cairo_t *cr, const chart *ch, int i)
{
    const cs_plot_series *s = &ch->series[i];
    double rgb[3];
    series_color(ch, i, rgb);
    csi_render_rgb(cr, rgb);
    cairo_set_line_width(cr, LINE_WIDTH);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    bool open = false;
    for (int64_t k = 0; k < s->count && !s->points_only; ++k) {
        if (!point_drawable(ch->def, s->x[k], s->y[k])) {
            open = false;
            continue;
        }
        double p[2];
        point_pixel(ch, s->x[k], s->y[k], p);
        if (open) {
            cairo_line_to(cr, p[0], p[1]);
        } else {
            cairo_move_to(cr, p[0], p[1]);
            /* a dot in case no neighbour follows (a zero-length round-capped segment) */
            cairo_close_path(cr);
            cairo_move_to(cr, p[0], p[1]);
        }
        open = true;
    }
    cairo_stroke(cr);
    if (!has_markers(s)) return;
    for (int64_t k = 0; k < s->count; ++k) {
        if (!point_drawable(ch->def, s->x[k], s->y[k])) continue;
        double p[2];
        point_pixel(ch, s->x[k], s->y[k], p);
        draw_marker(cr, s, p);
    }
}

/* Widest tick label of an axis (px, current font). */
static double labels_width(cairo_t *cr, const csi_plot_axis *a)
{
    double w = 0;
    char label[48];
    for (int k = 0; k < a->nmajor; ++k) {
        csi_plot_tick_label(a, a->major[k], label, sizeof label);
        w = fmax(w, csi_render_text_width(cr, label));
    }
    return w;
}

/* Legend entries are laid out left to right from x0, wrapping at x1; returns the rows used and,
 * when draw, draws them with the first baseline at y. */
static int legend_rows(cairo_t *cr, const chart *ch, double x0, double x1, double y, bool draw)
{
    csi_render_font(cr, TEXT_PX, false);
    double x = x0;
    int rows = 0;
    for (int i = 0; i < ch->nseries; ++i) {
        const char *label = ch->series[i].label;
        if (!label) continue;
        double w = LEGEND_SAMPLE + 6 + csi_render_text_width(cr, label);
        if (rows == 0) rows = 1;
        if (x > x0 && x + w > x1) {
            x = x0;
            ++rows;
        }
        if (draw) {
            double rgb[3], yy = y + (rows - 1) * LEGEND_ROW, mid[2] = {x + 0.5 * LEGEND_SAMPLE, yy - 4};
            series_color(ch, i, rgb);
            csi_render_rgb(cr, rgb);
            cairo_set_line_width(cr, LINE_WIDTH);
            if (!ch->series[i].points_only) {
                cairo_move_to(cr, x, yy - 4);
                cairo_line_to(cr, x + LEGEND_SAMPLE, yy - 4);
                cairo_stroke(cr);
            }
            if (has_markers(&ch->series[i])) draw_marker(cr, &ch->series[i], mid);
            csi_render_rgb(cr, csi_render_ink);
            csi_render_text(cr, x + LEGEND_SAMPLE + 6, yy, TEXT_PX, false, label);
        }
        x += w + 20;
    }
    return rows;
}

/* The plot area: what is left inside the margins once the title, the tick labels, the axis
 * labels and the legend have their room. */
static void chart_layout(cairo_t *cr, chart *ch, int *legend_lines)
{
    const cs_plot_def *d = ch->def;
    csi_render_font(cr, TEXT_PX, false);
    double ylabels = labels_width(cr, &ch->y), xlabels = labels_width(cr, &ch->x);
    double left = MARGIN + (d->ylabel ? TEXT_PX + 10 : 0) + ylabels + MAJOR_TICK + 4;
    double right = d->width - MARGIN - 0.5 * xlabels;
    *legend_lines = legend_rows(cr, ch, MARGIN, d->width - MARGIN, 0, false);
    double top = MARGIN + (d->title ? TITLE_PX + 12 : 0) + 0.5 * TEXT_PX;
    double bottom = d->height - MARGIN - *legend_lines * LEGEND_ROW - (d->xlabel ? TEXT_PX + 8 : 0) -
                    (MAJOR_TICK + TEXT_PX + 6);
    /* a picture too small for its labels still gets a (tiny) plot area */
    if (right < left + 10) left = right = 0.5 * d->width, left -= 5, right += 5;
    if (bottom < top + 10) top = bottom = 0.5 * d->height, top -= 5, bottom += 5;
    ch->rect[0] = left;
    ch->rect[1] = top;
    ch->rect[2] = right;
    ch->rect[3] = bottom;
}

static void draw_ticks(cairo_t *cr, const chart *ch)
{
    const double *r = ch->rect;
    char label[48];
    cairo_set_line_width(cr, 1);
    /* grid at the labelled ticks, below the data */
    csi_render_rgb(cr, grid_rgb);
    for (int k = 0; k < ch->x.nmajor; ++k) {
        double px = round(axis_pixel(&ch->x, ch->x.major[k], r[0], r[2])) + 0.5;
        cairo_move_to(cr, px, r[1]);
        cairo_line_to(cr, px, r[3]);
    }
    for (int k = 0; k < ch->y.nmajor; ++k) {
        double py = round(axis_pixel(&ch->y, ch->y.major[k], r[3], r[1])) + 0.5;
        cairo_move_to(cr, r[0], py);
        cairo_line_to(cr, r[2], py);
    }
    cairo_stroke(cr);
    csi_render_rgb(cr, csi_render_ink);
    csi_render_font(cr, TEXT_PX, false);
    for (int k = 0; k < ch->x.nmajor; ++k) {
        double px = axis_pixel(&ch->x, ch->x.major[k], r[0], r[2]);
        cairo_move_to(cr, px, r[3]);
        cairo_line_to(cr, px, r[3] + MAJOR_TICK);
        csi_plot_tick_label(&ch->x, ch->x.major[k], label, sizeof label);
        csi_render_text(cr, px - 0.5 * csi_render_text_width(cr, label), r[3] + MAJOR_TICK + TEXT_PX + 2,
                        TEXT_PX, false, label);
    }
    for (int k = 0; k < ch->y.nmajor; ++k) {
        double py = axis_pixel(&ch->y, ch->y.major[k], r[3], r[1]);
        cairo_move_to(cr, r[0], py);
        cairo_line_to(cr, r[0] - MAJOR_TICK, py);
        csi_plot_tick_label(&ch->y, ch->y.major[k], label, sizeof label);
        csi_render_text(cr, r[0] - MAJOR_TICK - 4 - csi_render_text_width(cr, label), py + 0.35 * TEXT_PX,
                        TEXT_PX, false, label);
    }
    for (int k = 0; k < ch->y.nminor; ++k) {
        double py = axis_pixel(&ch->y, ch->y.minor[k], r[3], r[1]);
        cairo_move_to(cr, r[0], py);
        cairo_line_to(cr, r[0] - MINOR_TICK, py);
    }
    cairo_stroke(cr);
}

static void draw_labels(cairo_t *cr, const chart *ch, int legend_lines)
{
    const cs_plot_def *d = ch->def;
    const double *r = ch->rect;
    csi_render_rgb(cr, csi_render_ink);
    if (d->title) csi_render_text(cr, MARGIN, MARGIN + TITLE_PX, TITLE_PX, true, d->title);
    csi_render_font(cr, TEXT_PX, false);
    if (d->xlabel) {
        double w = csi_render_text_width(cr, d->xlabel);
        csi_render_text(cr, 0.5 * (r[0] + r[2] - w), r[3] + MAJOR_TICK + 2 * TEXT_PX + 12, TEXT_PX, false,
                        d->xlabel);
    }
    if (d->ylabel) {
        double w = csi_render_text_width(cr, d->ylabel);
        cairo_save(cr);
        cairo_translate(cr, MARGIN + TEXT_PX, 0.5 * (r[1] + r[3] + w));
        cairo_rotate(cr, -0.5 * CS_PI);
        csi_render_text(cr, 0, 0, TEXT_PX, false, d->ylabel);
        cairo_restore(cr);
    }
    if (legend_lines > 0)
        legend_rows(cr, ch, MARGIN, d->width - MARGIN, d->height - MARGIN - (legend_lines - 1) * LEGEND_ROW - 4,
                    true);
}

static void draw_chart(cairo_t *cr, const void *ctx)
{
    chart ch = *(const chart *)ctx;
    int legend_lines;
    chart_axes(&ch);
    chart_layout(cr, &ch, &legend_lines);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_rectangle(cr, 0, 0, ch.def->width, ch.def->height); /* this chart's area (one panel of several) */
    cairo_fill(cr);
    draw_ticks(cr, &ch);
    /* markers on the limits stay whole; nothing else reaches past them */
    const double *r = ch.rect, pad = MARKER_RADIUS + 1;
    cairo_save(cr);
    const double ring = 2 * MARKER_RADIUS + LINE_WIDTH;
    cairo_rectangle(cr, r[0] - pad - ring, r[1] - pad - ring, r[2] - r[0] + 2 * (pad + ring), r[3] - r[1] + 2 * (pad + ring));
    cairo_clip(cr);
    for (int i = 0; i < ch.nseries; ++i) draw_series(cr, &ch, i);
    cairo_restore(cr);
    csi_render_rgb(cr, csi_render_ink);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, round(r[0]) + 0.5, round(r[1]) + 0.5, round(r[2]) - round(r[0]), round(r[3]) - round(r[1]));
    cairo_stroke(cr);
    draw_labels(cr, &ch, legend_lines);
}

/* ---------------------------------------------------------------------------------- */
/* Entry */

static cs_status plot_check(const char *path, const cs_plot_series *series, int nseries, const cs_plot_def *d,
                            cs_error *err)
{
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "plot: no output path");
    if (nseries < 0) return cs_error_set(err, CS_ERR_INVALID, "%s: plot: %d series", path, nseries);
    if (nseries > 0 && !series) return cs_error_set(err, CS_ERR_INVALID, "%s: plot: no series array", path);
    if (d->width < 100 || d->height < 100 || d->width > 10000 || d->height > 10000)
        return cs_error_set(err, CS_ERR_INVALID, "%s: plot size %dx%d is outside 100..10000", path, d->width,
                            d->height);
    for (int i = 0; i < nseries; ++i) {
        const cs_plot_series *s = &series[i];
        if (s->count < 0)
            return cs_error_set(err, CS_ERR_INVALID, "%s: plot series %d has a negative count", path, i);
        if (s->count > 0 && (!s->x || !s->y))
            return cs_error_set(err, CS_ERR_INVALID, "%s: plot series %d has no %s values", path, i,
                                s->x ? "y" : "x");
        bool unit = true;
        for (int c = 0; c < 3; ++c) unit = unit && s->color[c] >= 0 && s->color[c] <= 1;
        if (!unit && !automatic_color(s))
            return cs_error_set(err, CS_ERR_INVALID,
                                "%s: plot series %d colour is neither RGB in [0, 1] nor all negative", path, i);
    }
    return CS_OK;
}

cs_status cs_plot_png(const char *path, const cs_plot_series *series, int nseries, const cs_plot_def *def,
                      cs_error *err)
{
    cs_plot_def d = def ? *def : cs_plot_def_default();
    cs_status st = plot_check(path, series, nseries, &d, err);
    if (st != CS_OK) return st;
    chart ch;
    memset(&ch, 0, sizeof ch);
    ch.series = series;
    ch.nseries = nseries;
    ch.def = &d;
    return csi_render_png(path, d.width, d.height, draw_chart, &ch, err);
}

/* The panels of cs_plot_panels_png, each a chart in its own band. */
typedef struct panels_job {
    const cs_plot_panel *panels;
    cs_plot_def *defs;
    int npanels;
    int band; /* pixels per panel */
} panels_job;

static void draw_panels(cairo_t *cr, const void *ctx)
{
    const panels_job *job = ctx;
    for (int k = 0; k < job->npanels; ++k) {
        chart ch;
        memset(&ch, 0, sizeof ch);
        ch.series = job->panels[k].series;
        ch.nseries = job->panels[k].nseries;
        ch.def = &job->defs[k];
        cairo_save(cr);
        cairo_translate(cr, 0, (double)k * job->band);
        draw_chart(cr, &ch);
        cairo_restore(cr);
    }
}

cs_status cs_plot_panels_png(const char *path, const cs_plot_panel *panels, int npanels, int width, int height,
                             cs_error *err)
{
    if (npanels < 1 || !panels) return cs_error_set(err, CS_ERR_INVALID, "%s: plot: no panels", path ? path : "?");
    if (height / npanels < 100)
        return cs_error_set(err, CS_ERR_INVALID, "%s: plot: %d panels need at least %d px of height, not %d",
                            path ? path : "?", npanels, 100 * npanels, height);
    cs_plot_def *defs = cs_malloc(sizeof *defs * (size_t)npanels);
    if (!defs) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = CS_OK;
    for (int k = 0; k < npanels && st == CS_OK; ++k) {
        defs[k] = panels[k].def;
        defs[k].width = width, defs[k].height = height / npanels;
        st = plot_check(path, panels[k].series, panels[k].nseries, &defs[k], err);
    }
    if (st == CS_OK) {
        panels_job job = {panels, defs, npanels, height / npanels};
        st = csi_render_png(path, width, height, draw_panels, &job, err);
    }
    cs_free(defs);
    return st;
}
