/* PNG pictures of polylines with cairo (see include/cshell/render.h). */
#include "cshell/render.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/render_internal.h"

enum {
    CS_TITLE_PX = 20,    /* title font size */
    CS_SUBTITLE_PX = 14, /* subtitle, legend and colour bar font size */
    CS_BAR_BAND = 130,   /* width reserved on the right for the colour bar */
    CS_LEGEND_BAND = 34, /* height reserved at the bottom for the legend */
    CS_MARK = 7,         /* marker half-size (px) */
    CS_FORCE_ARROW = 56, /* force arrow length in the plot (px) */
    CS_LEGEND_ARROW = 30 /* and in the legend */
};

cs_render_def cs_render_def_default(void)
{
    cs_render_def d;
    d.width = 1200;
    d.height = 800;
    d.margin = 40;
    d.azimuth_deg = -45;
    d.elevation_deg = 35.264389682754654; /* atan(1/sqrt(2)): the isometric elevation */
    d.views = 1;
    return d;
}

void cs_render_colormap(double t, double rgb[3])
{
    /* dark blue -> blue -> green -> orange -> red: sequential, readable on white */
    static const double stops[5][3] = {{0.17, 0.20, 0.58},
                                       {0.10, 0.52, 0.82},
                                       {0.18, 0.68, 0.38},
                                       {0.96, 0.62, 0.10},
                                       {0.80, 0.08, 0.10}};
    if (!(t > 0)) t = 0;
    if (t > 1) t = 1;
    double s = t * 4;
    int k = s >= 4 ? 3 : (int)s;
    double f = s - k;
    for (int c = 0; c < 3; ++c) rgb[c] = (1 - f) * stops[k][c] + f * stops[k + 1][c];
}

/* Parallel projection onto the screen basis (right, up), then scale and offset in pixels. */
typedef struct view {
    double right[3], up[3], toward[3]; /* screen basis and the direction towards the viewer */
    double scale, ox, oy;              /* pixel = (ox + scale*s_x, oy - scale*s_y) */
} view;

static void view_basis(const cs_render_def *def, view *v)
{
    double a = def->azimuth_deg * CS_PI / 180, e = def->elevation_deg * CS_PI / 180;
    double to_viewer[3] = {cos(e) * cos(a), cos(e) * sin(a), sin(e)};
    memcpy(v->toward, to_viewer, sizeof to_viewer);
    /* right = z x to_viewer (horizontal), up = to_viewer x right */
    v->right[0] = -sin(a);
    v->right[1] = cos(a);
    v->right[2] = 0;
    v->up[0] = to_viewer[1] * v->right[2] - to_viewer[2] * v->right[1];
    v->up[1] = to_viewer[2] * v->right[0] - to_viewer[0] * v->right[2];
    v->up[2] = to_viewer[0] * v->right[1] - to_viewer[1] * v->right[0];
}

static void view_plane(const view *v, const double p[3], double s[2])
{
    s[0] = v->right[0] * p[0] + v->right[1] * p[1] + v->right[2] * p[2];
    s[1] = v->up[0] * p[0] + v->up[1] * p[1] + v->up[2] * p[2];
}

static void view_pixel(const view *v, const double p[3], double px[2])
{
    double s[2];
    view_plane(v, p, s);
    px[0] = v->ox + v->scale * s[0];
    px[1] = v->oy - v->scale * s[1];
}

static void bbox_add(double box[4], const double p[3], const view *v)
{
    double s[2];
    view_plane(v, p, s);
    if (s[0] < box[0]) box[0] = s[0];
    if (s[1] < box[1]) box[1] = s[1];
    if (s[0] > box[2]) box[2] = s[0];
    if (s[1] > box[3]) box[3] = s[1];
}

/* Screen-plane box (s_x, s_y) of everything drawn, in the view's basis (scale not yet set). */
static void view_box(const cs_render_scene *sc, const view *v, double box[4])
{
    box[0] = box[1] = INFINITY, box[2] = box[3] = -INFINITY;
    for (int64_t i = 0; i < sc->npolylines; ++i)
        for (int64_t k = 0; k < sc->polylines[i].count; ++k)
            bbox_add(box, sc->polylines[i].points + 3 * k, v);
    for (int64_t i = 0; i < sc->nmarkers; ++i) bbox_add(box, sc->markers[i].position, v);
    if (!(box[2] >= box[0])) box[0] = box[1] = box[2] = box[3] = 0;
}

/* The largest scale that fits box into the rectangle [x0, x1] x [y0, y1]. */
static double view_fit_scale(const double box[4], const double rect[4])
{
    double bw = box[2] - box[0], bh = box[3] - box[1];
    double w = rect[2] - rect[0], h = rect[3] - rect[1];
    double ext = bw > bh ? bw : bh;
    if (!(ext > 0)) ext = 1; /* a single point: any scale */
    double scale = fmin(bw > 0 ? w / bw : INFINITY, bh > 0 ? h / bh : INFINITY);
    return isfinite(scale) ? scale : fmin(w, h) / ext;
}

/* Centre box in rect at the given scale. */
static void view_place(const double box[4], const double rect[4], double scale, view *v)
{
    v->scale = scale;
    v->ox = 0.5 * (rect[0] + rect[2]) - v->scale * 0.5 * (box[0] + box[2]);
    v->oy = 0.5 * (rect[1] + rect[3]) + v->scale * 0.5 * (box[1] + box[3]);
}

/* Scalar range [lo, hi] of the colour map (never empty). */
static void scalar_range(const cs_render_scene *sc, double range[2])
{
    range[0] = sc->scalar_min;
    range[1] = sc->scalar_max;
    if (!(sc->scalar_min < sc->scalar_max)) {
        range[0] = INFINITY;
        range[1] = -INFINITY;
        for (int64_t i = 0; i < sc->npolylines; ++i) {
            const cs_render_polyline *pl = &sc->polylines[i];
            for (int64_t k = 0; pl->values && k < pl->count; ++k) {
                range[0] = fmin(range[0], pl->values[k]);
                range[1] = fmax(range[1], pl->values[k]);
            }
        }
    }
    if (!(range[0] <= range[1])) range[0] = range[1] = 0;
    if (!(range[1] > range[0])) range[1] = range[0] + (range[0] != 0 ? fabs(range[0]) * 0.1 : 1);
}

static void value_rgb(double value, const double range[2], double rgb[3])
{
    cs_render_colormap((value - range[0]) / (range[1] - range[0]), rgb);
}

static double line_width(const cs_render_polyline *pl) { return pl->width > 0 ? pl->width : 3; }

/* One segment per edge with a linear gradient between its vertex colours. */
static void draw_scalar_polyline(cairo_t *cr, const view *v, const cs_render_polyline *pl,
                                    const double range[2])
{
    for (int64_t k = 0; k + 1 < pl->count; ++k) {
        double a[2], b[2], ca[3], cb[3];
        view_pixel(v, pl->points + 3 * k, a);
        view_pixel(v, pl->points + 3 * (k + 1), b);
        value_rgb(pl->values[k], range, ca);
        value_rgb(pl->values[k + 1], range, cb);
        cairo_pattern_t *g = cairo_pattern_create_linear(a[0], a[1], b[0], b[1]);
        cairo_pattern_add_color_stop_rgb(g, 0, ca[0], ca[1], ca[2]);
        cairo_pattern_add_color_stop_rgb(g, 1, cb[0], cb[1], cb[2]);
        cairo_set_source(cr, g);
        cairo_move_to(cr, a[0], a[1]);
        cairo_line_to(cr, b[0], b[1]);
        cairo_stroke(cr);
        cairo_pattern_destroy(g);
    }
}

static void draw_polyline(cairo_t *cr, const view *v, const cs_render_polyline *pl,
                             const double range[2])
{
    if (pl->count < 2) return;
    cairo_set_line_width(cr, line_width(pl));
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    if (pl->values) {
        draw_scalar_polyline(cr, v, pl, range);
        return;
    }
    for (int64_t k = 0; k < pl->count; ++k) {
        double a[2];
        view_pixel(v, pl->points + 3 * k, a);
        if (k == 0)
            cairo_move_to(cr, a[0], a[1]);
        else
            cairo_line_to(cr, a[0], a[1]);
    }
    csi_render_rgb(cr, pl->color);
    cairo_stroke(cr);
}

/* Arrow of fixed pixel length whose tip is at (x, y), pointing along screen direction d. */
static void draw_arrow(cairo_t *cr, double x, double y, const double d[2], double len)
{
    double n = hypot(d[0], d[1]);
    if (!(n > 1e-9)) { /* pointing at the viewer: a circled dot */
        cairo_arc(cr, x, y, CS_MARK, 0, 2 * CS_PI);
        cairo_stroke(cr);
        cairo_arc(cr, x, y, 2, 0, 2 * CS_PI);
        cairo_fill(cr);
        return;
    }
    double ux = d[0] / n, uy = d[1] / n, head = 11;
    cairo_move_to(cr, x - ux * len, y - uy * len);
    cairo_line_to(cr, x - ux * head, y - uy * head);
    cairo_stroke(cr);
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x - ux * head - uy * head * 0.45, y - uy * head + ux * head * 0.45);
    cairo_line_to(cr, x - ux * head + uy * head * 0.45, y - uy * head - ux * head * 0.45);
    cairo_close_path(cr);
    cairo_fill(cr);
}

/* A marker symbol centred at pixel (x, y); force arrows end there, along screen direction d. */
static void draw_symbol(cairo_t *cr, cs_render_marker_kind kind, double x, double y,
                           const double d[2], double arrow_len)
{
    const double m = CS_MARK;
    cairo_set_line_width(cr, 2);
    csi_render_rgb(cr, csi_render_ink);
    switch (kind) {
    case CS_RENDER_MARKER_CLAMP:
        cairo_rectangle(cr, x - m, y - m, 2 * m, 2 * m);
        cairo_fill(cr);
        break;
    case CS_RENDER_MARKER_PIN:
        cairo_move_to(cr, x, y - m);
        cairo_line_to(cr, x + m, y + m);
        cairo_line_to(cr, x - m, y + m);
        cairo_close_path(cr);
        cairo_fill(cr);
        break;
    case CS_RENDER_MARKER_DISPLACEMENT:
        cairo_move_to(cr, x, y - m - 2);
        cairo_line_to(cr, x + m + 2, y);
        cairo_line_to(cr, x, y + m + 2);
        cairo_line_to(cr, x - m - 2, y);
        cairo_close_path(cr);
        cairo_stroke(cr);
        break;
    case CS_RENDER_MARKER_TWIST:
        cairo_rectangle(cr, x - m, y - m, 2 * m, 2 * m);
        cairo_fill(cr);
        cairo_arc(cr, x, y, 2 * m, 0.2 * CS_PI, 1.8 * CS_PI);
        cairo_stroke(cr);
        break;
    case CS_RENDER_MARKER_FORCE:
        cairo_set_source_rgb(cr, 0.75, 0.05, 0.45);
        draw_arrow(cr, x, y, d, arrow_len);
        break;
    case CS_RENDER_MARKER_POINT:
        cairo_new_sub_path(cr);
        cairo_arc(cr, x, y, m + 3, 0, 2 * CS_PI);
        cairo_stroke(cr);
        break;
    }
}

/* A marker's text beside it, above and to the right (to the left where it would leave rect). */
static void draw_marker_text(cairo_t *cr, const view *v, const cs_render_marker *mk, const double rect[4])
{
    if (!mk->text) return;
    double p[2];
    view_pixel(v, mk->position, p);
    csi_render_font(cr, CS_SUBTITLE_PX, false);
    double w = csi_render_text_width(cr, mk->text), x = p[0] + CS_MARK + 6, y = p[1] - CS_MARK - 6;
    if (x + w > rect[2]) x = p[0] - CS_MARK - 6 - w;
    if (y - CS_SUBTITLE_PX < rect[1]) y = p[1] + CS_MARK + 6 + CS_SUBTITLE_PX;
    csi_render_rgb(cr, csi_render_ink);
    csi_render_text(cr, x, y, CS_SUBTITLE_PX, false, mk->text);
}

static void draw_marker(cairo_t *cr, const view *v, const cs_render_marker *mk)
{
    double p[2], s[2] = {0, 0};
    view_pixel(v, mk->position, p);
    if (mk->kind == CS_RENDER_MARKER_FORCE) {
        view_plane(v, mk->direction, s);
        double n =
            fmax(fabs(mk->direction[0]), fmax(fabs(mk->direction[1]), fabs(mk->direction[2])));
        /* compare with the 3D length so a force along the view line counts as "at the viewer" */
        s[0] = n > 0 ? s[0] / n : 0;
        s[1] = n > 0 ? -s[1] / n : 0;
    }
    draw_symbol(cr, mk->kind, p[0], p[1], s, CS_FORCE_ARROW);
}

static void draw_colorbar(cairo_t *cr, const cs_render_scene *sc, const double range[2],
                             const double rect[4])
{
    double unit = sc->scalar_unit > 0 ? sc->scalar_unit : 1;
    double x = rect[2] + 30, w = 22, y0 = rect[1] + 30, y1 = rect[3] - 10;
    cairo_pattern_t *g = cairo_pattern_create_linear(0, y1, 0, y0);
    for (int k = 0; k <= 16; ++k) {
        double c[3];
        cs_render_colormap(k / 16.0, c);
        cairo_pattern_add_color_stop_rgb(g, k / 16.0, c[0], c[1], c[2]);
    }
    cairo_rectangle(cr, x, y0, w, y1 - y0);
    cairo_set_source(cr, g);
    cairo_fill_preserve(cr);
    cairo_pattern_destroy(g);
    csi_render_rgb(cr, csi_render_ink);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);
    csi_render_font(cr, CS_SUBTITLE_PX, false);
    double caption = csi_render_text_width(cr, sc->scalar_label);
    csi_render_text(cr, fmin(rect[2] + 10, rect[2] + CS_BAR_BAND - caption), rect[1] + 12, CS_SUBTITLE_PX,
            false, sc->scalar_label);
    double lo = range[0] / unit, hi = range[1] / unit, step = csi_render_nice_step(hi - lo, 5);
    for (double t = ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step) {
        double y = y1 - (t - lo) / (hi - lo) * (y1 - y0);
        char label[32];
        snprintf(label, sizeof label, "%g", fabs(t) < 1e-9 * step ? 0.0 : t);
        cairo_move_to(cr, x + w, y);
        cairo_line_to(cr, x + w + 5, y);
        cairo_stroke(cr);
        csi_render_text(cr, x + w + 8, y + 5, CS_SUBTITLE_PX, false, label);
    }
}

/* Small x/y/z axis triad at the plot's bottom-left corner, so the view can be read. */
static void draw_axes(cairo_t *cr, const view *v, const double rect[4])
{
    static const char *names[3] = {"x", "y", "z"};
    double ox = rect[0] + 45, oy = rect[3] - 45;
    cairo_set_line_width(cr, 1.5);
    for (int a = 0; a < 3; ++a) {
        double e[3] = {a == 0, a == 1, a == 2}, s[2];
        view_plane(v, e, s);
        double d[2] = {s[0], -s[1]}, n = hypot(d[0], d[1]);
        cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
        cairo_new_path(cr); /* no line from the previous label's end into the symbol */
        draw_arrow(cr, ox + 36 * d[0], oy + 36 * d[1], d, 36);
        /* an axis towards the viewer (a circled dot at the origin) is named beside its ring,
         * below and right of it, not on the other arrows' common origin */
        double lx = n > 0.2 ? ox + 48 * d[0] - 4 : ox + CS_MARK + 3, ly = n > 0.2 ? oy + 48 * d[1] + 5 : oy + CS_MARK + 13;
        csi_render_text(cr, lx, ly, CS_SUBTITLE_PX, false, names[a]);
    }
}

static const char *marker_names[CS_RENDER_MARKER_KINDS] = {
    "clamp", "pin", "prescribed displacement", "twisted clamp", "force", "point"};

/* Legend along the bottom: labelled polylines (each label once), then marker kinds present. */
static void draw_legend(cairo_t *cr, const cs_render_scene *sc, double x, double y,
                           const double range[2])
{
    csi_render_font(cr, CS_SUBTITLE_PX, false);
    for (int64_t i = 0; i < sc->npolylines; ++i) {
        const cs_render_polyline *pl = &sc->polylines[i];
        bool seen = false;
        for (int64_t j = 0; j < i && !seen; ++j)
            seen =
                sc->polylines[j].label && pl->label && !strcmp(sc->polylines[j].label, pl->label);
        if (!pl->label || seen) continue;
        double c[3];
        if (pl->values)
            value_rgb(0.5 * (range[0] + range[1]), range, c);
        else
            memcpy(c, pl->color, sizeof c);
        csi_render_rgb(cr, c);
        cairo_set_line_width(cr, line_width(pl));
        cairo_move_to(cr, x, y - 5);
        cairo_line_to(cr, x + 28, y - 5);
        cairo_stroke(cr);
        csi_render_rgb(cr, csi_render_ink);
        csi_render_text(cr, x + 36, y, CS_SUBTITLE_PX, false, pl->label);
        x += 36 + csi_render_text_width(cr, pl->label) + 24;
    }
    for (int k = 0; k < CS_RENDER_MARKER_POINT; ++k) { /* points are named in place */
        bool present = false;
        for (int64_t i = 0; i < sc->nmarkers && !present; ++i)
            present = (int)sc->markers[i].kind == k;
        if (!present) continue;
        const double right[2] = {1, 0};
        bool arrow = k == CS_RENDER_MARKER_FORCE;
        draw_symbol(cr, (cs_render_marker_kind)k, arrow ? x + CS_LEGEND_ARROW : x + 8, y - 5,
                       right, CS_LEGEND_ARROW);
        csi_render_rgb(cr, csi_render_ink);
        double at = x + (arrow ? CS_LEGEND_ARROW + 8 : 26);
        csi_render_text(cr, at, y, CS_SUBTITLE_PX, false, marker_names[k]);
        x = at + csi_render_text_width(cr, marker_names[k]) + 24;
    }
}

static bool scene_has_scalars(const cs_render_scene *sc)
{
    for (int64_t i = 0; i < sc->npolylines; ++i)
        if (sc->polylines[i].values) return true;
    return false;
}

static cs_status scene_check(const char *path, const cs_render_scene *sc, const cs_render_def *def, cs_error *err)
{
    if (def->width < 64 || def->height < 64 || def->width > 16384 || def->height > 16384)
        return cs_error_set(err, CS_ERR_INVALID, "picture size %dx%d is outside 64..16384",
                            def->width, def->height);
    if (!(def->margin >= 0) || !isfinite(def->azimuth_deg) || !isfinite(def->elevation_deg))
        return cs_error_set(err, CS_ERR_INVALID, "picture margin or view angles are invalid");
    if (def->views != 1 && def->views != 3)
        return cs_error_set(err, CS_ERR_INVALID, "%s: picture views: %d (1 or 3)", path, def->views);
    for (int64_t i = 0; i < sc->npolylines; ++i) {
        const cs_render_polyline *pl = &sc->polylines[i];
        if (pl->count < 0 || (pl->count > 0 && !pl->points))
            return cs_error_set(err, CS_ERR_INVALID, "polyline %" PRId64 " has no points", i);
        if (!isfinite(pl->tube_width))
            return cs_error_set(err, CS_ERR_INVALID, "%s: polyline %" PRId64 " of the picture has a tube width of %g",
                                path, i, pl->tube_width);
        if (!cs_all_finite(pl->points, 3 * (size_t)pl->count) ||
            (pl->values && !cs_all_finite(pl->values, (size_t)pl->count)))
            return cs_error_set(err, CS_ERR_INVALID, "%s: polyline %" PRId64 " of the picture (%s) is not finite",
                                path, i, pl->values && !cs_all_finite(pl->values, (size_t)pl->count) ? "its values"
                                                                                                  : "its points");
    }
    for (int64_t i = 0; i < sc->nmarkers; ++i)
        if (!cs_all_finite(sc->markers[i].position, 3) ||
            !cs_all_finite(sc->markers[i].direction, 3))
            return cs_error_set(err, CS_ERR_INVALID, "%s: marker %" PRId64 " of the picture is not finite", path, i);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Shaded tubes, back to front */

/* One tube edge to draw: polyline i, edge k, and the depth of its midpoint towards the viewer. */
typedef struct tube_edge {
    double depth;
    int64_t i, k;
} tube_edge;

static int cmp_depth(const void *a, const void *b)
{
    double x = ((const tube_edge *)a)->depth, y = ((const tube_edge *)b)->depth;
    return (x > y) - (x < y);
}

static bool is_tube(const cs_render_polyline *pl) { return pl->tube_width > 0 && pl->count >= 2; }

/* Number of tube edges of the scene (the scratch that tube_edges fills). */
static int64_t tube_edge_count(const cs_render_scene *sc)
{
    int64_t count = 0;
    for (int64_t i = 0; i < sc->npolylines; ++i)
        if (is_tube(&sc->polylines[i])) count += sc->polylines[i].count - 1;
    return count;
}

/* The edges of every tube into e (tube_edge_count entries), farthest first (ascending depth along
 * the direction to the viewer); their number in *n. */
static void tube_edges(const cs_render_scene *sc, const view *v, tube_edge *e, int64_t *n)
{
    *n = 0;
    for (int64_t i = 0; i < sc->npolylines; ++i) {
        const cs_render_polyline *pl = &sc->polylines[i];
        if (!is_tube(pl)) continue;
        for (int64_t k = 0; k + 1 < pl->count; ++k) {
            const double *a = pl->points + 3 * k, *b = a + 3;
            double d = 0;
            for (int c = 0; c < 3; ++c) d += 0.5 * (a[c] + b[c]) * v->toward[c];
            e[(*n)++] = (tube_edge){d, i, k};
        }
    }
    if (*n > 0) qsort(e, (size_t)*n, sizeof *e, cmp_depth);
}

/* One tube edge from pixel a to b, w px wide, colour rgb: across it (t from -1 to 1) the surface
 * normal of a cylinder seen side on, n = t p + sqrt(1 - t²) toward (p the screen perpendicular),
 * lit by the light (view coordinates right, up, toward) with a quarter of ambient light; fade
 * darkens the whole edge with its depth. Round caps close the joints between edges. */
static void draw_tube_edge(cairo_t *cr, const double a[2], const double b[2], double w, const double rgb[3],
                           double fade)
{
    static const double light[3] = {-0.2540002540003810, 0.3810003810005715, 0.8890008890013335}; /* (-2, 3, 7)/|.| */
    double dx = b[0] - a[0], dy = b[1] - a[1], len = hypot(dx, dy);
    double px = len > 1e-9 ? -dy / len : 1, py = len > 1e-9 ? dx / len : 0; /* pixel perpendicular */
    double mx = 0.5 * (a[0] + b[0]), my = 0.5 * (a[1] + b[1]);
    cairo_pattern_t *g = cairo_pattern_create_linear(mx - 0.5 * w * px, my - 0.5 * w * py, mx + 0.5 * w * px,
                                                     my + 0.5 * w * py);
    for (int k = 0; k <= 8; ++k) {
        double t = -1 + k / 4.0, nt = sqrt(fmax(0, 1 - t * t));
        /* pixel y grows downwards: the perpendicular's "up" component is -py */
        double lit = fmax(0, t * px * light[0] - t * py * light[1] + nt * light[2]);
        double sh = (0.25 + 0.75 * lit) * fade;
        cairo_pattern_add_color_stop_rgb(g, k / 8.0, rgb[0] * sh, rgb[1] * sh, rgb[2] * sh);
    }
    cairo_set_source(cr, g);
    cairo_set_line_width(cr, w);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_new_path(cr);
    cairo_move_to(cr, a[0], a[1]);
    cairo_line_to(cr, b[0], b[1]);
    cairo_stroke(cr);
    cairo_pattern_destroy(g);
}

/* The tubes of the scene back to front (e: scratch of tube_edge_count entries); the farthest edge
 * is 45 % darker than the nearest. */
static void draw_tubes(cairo_t *cr, const cs_render_scene *sc, const view *v, const double range[2], tube_edge *e)
{
    int64_t n = 0;
    tube_edges(sc, v, e, &n);
    if (n == 0) return;
    double d0 = e[0].depth, d1 = e[n - 1].depth;
    for (int64_t m = 0; m < n; ++m) {
        const cs_render_polyline *pl = &sc->polylines[e[m].i];
        int64_t k = e[m].k;
        double a[2], b[2], rgb[3];
        view_pixel(v, pl->points + 3 * k, a);
        view_pixel(v, pl->points + 3 * k + 3, b);
        if (pl->values)
            value_rgb(0.5 * (pl->values[k] + pl->values[k + 1]), range, rgb);
        else
            memcpy(rgb, pl->color, sizeof rgb);
        double far = d1 > d0 ? (d1 - e[m].depth) / (d1 - d0) : 0;
        draw_tube_edge(cr, a, b, fmax(2, pl->tube_width * v->scale), rgb, 1 - 0.45 * far);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Dimensions */

/* Scale bar at the plot's lower right: a 1-2-5 length of about 150 px, with its length. */
static void draw_scale_bar(cairo_t *cr, const view *v, const double rect[4])
{
    if (!(v->scale > 0) || !isfinite(v->scale)) return;
    double L = csi_render_nice_step(150 / v->scale, 1), px = L * v->scale;
    double x1 = rect[2] - 10, x0 = x1 - px, y = rect[3] - 12;
    csi_render_rgb(cr, csi_render_ink);
    cairo_set_line_width(cr, 2);
    cairo_new_path(cr);
    cairo_move_to(cr, x0, y - 5), cairo_line_to(cr, x0, y + 5);
    cairo_move_to(cr, x0, y), cairo_line_to(cr, x1, y);
    cairo_move_to(cr, x1, y - 5), cairo_line_to(cr, x1, y + 5);
    cairo_stroke(cr);
    char label[48];
    snprintf(label, sizeof label, "%g m", L);
    csi_render_font(cr, CS_SUBTITLE_PX, false);
    double w = csi_render_text_width(cr, label);
    csi_render_text(cr, 0.5 * (x0 + x1 - w), y - 9, CS_SUBTITLE_PX, false, label);
}

/* "span X x Y m, rise Z m": the extents of the polylines' points in x, y and z. */
static void extents_text(const cs_render_scene *sc, char *buf, size_t size)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t i = 0; i < sc->npolylines; ++i)
        for (int64_t k = 0; k < sc->polylines[i].count; ++k)
            for (int c = 0; c < 3; ++c)
                lo[c] = fmin(lo[c], sc->polylines[i].points[3 * k + c]), hi[c] = fmax(hi[c], sc->polylines[i].points[3 * k + c]);
    if (!(hi[0] >= lo[0])) {
        buf[0] = 0;
        return;
    }
    snprintf(buf, size, "span %.3g x %.3g m, rise %.3g m", hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

/* ---------------------------------------------------------------------------------- */
/* Views and the whole picture */

/* One view of the scene in rect at v (placed): lines, tubes, markers, axis triad, scale bar. */
static void draw_view(cairo_t *cr, const cs_render_scene *sc, const view *v, const double rect[4],
                      const double range[2], tube_edge *scratch)
{
    for (int64_t i = 0; i < sc->npolylines; ++i)
        if (!is_tube(&sc->polylines[i])) draw_polyline(cr, v, &sc->polylines[i], range);
    draw_tubes(cr, sc, v, range, scratch);
    for (int64_t i = 0; i < sc->nmarkers; ++i) draw_marker(cr, v, &sc->markers[i]);
    for (int64_t i = 0; i < sc->nmarkers; ++i) draw_marker_text(cr, v, &sc->markers[i], rect);
    draw_axes(cr, v, rect);
    if (sc->dimensions) draw_scale_bar(cr, v, rect);
}

static void draw_scene(cairo_t *cr, const cs_render_scene *sc, const cs_render_def *def, tube_edge *scratch)
{
    bool bar = sc->scalar_label && scene_has_scalars(sc);
    double top =
        def->margin + (sc->title ? CS_TITLE_PX + 10 : 0) + (sc->subtitle ? CS_SUBTITLE_PX + 8 : 0);
    double rect[4] = {def->margin, top + 20, def->width - def->margin - (bar ? CS_BAR_BAND : 0),
                      def->height - def->margin - CS_LEGEND_BAND};
    double range[2];
    scalar_range(sc, range);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    /* the panes: one, or top (upper left), isometric (upper right), front (lower left) */
    static const double sheet[3][2] = {{-90, 90}, {-45, 35.264389682754654}, {-90, 0}};
    static const char *const sheet_names[3] = {"top", "isometric", "front (from -y)"};
    int nv = def->views == 3 ? 3 : 1;
    view v[3];
    double panes[3][4], boxes[3][4], scale = INFINITY;
    for (int k = 0; k < nv; ++k) {
        cs_render_def dk = *def;
        if (nv == 3) dk.azimuth_deg = sheet[k][0], dk.elevation_deg = sheet[k][1];
        view_basis(&dk, &v[k]);
        double *r = panes[k], hw = 0.5 * (rect[2] - rect[0]), hh = 0.5 * (rect[3] - rect[1]);
        if (nv == 1) memcpy(r, rect, sizeof rect);
        else r[0] = rect[0] + (k == 1) * hw, r[1] = rect[1] + (k == 2) * hh, r[2] = r[0] + hw, r[3] = r[1] + hh;
        /* inset so that line caps, tubes and marker symbols stay inside the plot */
        double inset[4] = {r[0] + 20, r[1] + 20 + (nv == 3) * CS_SUBTITLE_PX, r[2] - 20, r[3] - 20};
        view_box(sc, &v[k], boxes[k]);
        scale = fmin(scale, view_fit_scale(boxes[k], inset));
    }
    for (int k = 0; k < nv; ++k) {
        double *r = panes[k];
        double inset[4] = {r[0] + 20, r[1] + 20 + (nv == 3) * CS_SUBTITLE_PX, r[2] - 20, r[3] - 20};
        view_place(boxes[k], inset, scale, &v[k]);
        draw_view(cr, sc, &v[k], r, range, scratch);
        if (nv == 3) {
            csi_render_rgb(cr, csi_render_ink);
            csi_render_text(cr, r[0] + 4, r[1] + CS_SUBTITLE_PX, CS_SUBTITLE_PX, true, sheet_names[k]);
        }
    }
    if (bar) draw_colorbar(cr, sc, range, rect);
    csi_render_rgb(cr, csi_render_ink);
    double y = def->margin + CS_TITLE_PX;
    if (sc->title) csi_render_text(cr, def->margin, y, CS_TITLE_PX, true, sc->title);
    if (sc->subtitle)
        csi_render_text(cr, def->margin, y + (sc->title ? CS_SUBTITLE_PX + 10 : 0), CS_SUBTITLE_PX, false,
                sc->subtitle);
    double x = def->margin;
    if (sc->dimensions) { /* the extents first on the bottom line, then the legend */
        char ext[128];
        extents_text(sc, ext, sizeof ext);
        csi_render_rgb(cr, csi_render_ink);
        csi_render_text(cr, x, def->height - def->margin, CS_SUBTITLE_PX, false, ext);
        csi_render_font(cr, CS_SUBTITLE_PX, false);
        x += csi_render_text_width(cr, ext) + 30;
    }
    draw_legend(cr, sc, x, def->height - def->margin, range);
}

/* What draw_scene needs, passed through csi_render_png. */
typedef struct scene_job {
    const cs_render_scene *scene;
    const cs_render_def *def;
    tube_edge *edges; /* scratch for the tube edges' drawing order */
} scene_job;

static void draw_job(cairo_t *cr, const void *ctx)
{
    const scene_job *job = ctx;
    draw_scene(cr, job->scene, job->def, job->edges);
}

cs_status cs_render_polylines_png(const char *path, const cs_render_scene *scene,
                                  const cs_render_def *def, cs_error *err)
{
    if (!path || !scene) return cs_error_set(err, CS_ERR_INVALID, "picture: no path or scene");
    cs_render_def d = def ? *def : cs_render_def_default();
    cs_status st = scene_check(path, scene, &d, err);
    if (st != CS_OK) return st;
    int64_t ne = tube_edge_count(scene);
    scene_job job = {scene, &d, ne > 0 ? cs_malloc(sizeof(tube_edge) * (size_t)ne) : NULL};
    if (ne > 0 && !job.edges) return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", path);
    st = csi_render_png(path, d.width, d.height, draw_job, &job, err);
    cs_free(job.edges);
    return st;
}
