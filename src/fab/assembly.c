/* Assembly sheet of a layout: the flat beams as drawn in the design, with beam names, joint IDs
 * and arrows at every joint that show which way it turns as the C-shell deploys (include/cshell/
 * fab.h). Drawn with cairo as SVG, PDF or PNG; glyphs are outlines in every format. */
#include <cairo/cairo.h> /* the build adds no -I for cairo */
#include <cairo/cairo-pdf.h>
#include <cairo/cairo-svg.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/io.h"
#include "fab_internal.h"

typedef struct as_ctx {
    cs_atomic_file *af;
    cs_error *err;
    bool failed;
} as_ctx;

static cairo_status_t as_write(void *closure, const unsigned char *data, unsigned int length)
{
    as_ctx *c = closure;
    if (cs_atomic_write(c->af, data, length, c->err) != CS_OK) c->failed = true;
    return c->failed ? CAIRO_STATUS_WRITE_ERROR : CAIRO_STATUS_SUCCESS;
}

typedef struct as_page {
    double x0, y1, margin, top, scale; /* page point = scale * (margin + x - x0, top + y1 - y) */
} as_page;

static void as_to_page(const as_page *p, const double *xy, double *u, double *v)
{
    *u = p->scale * (p->margin + xy[0] - p->x0), *v = p->scale * (p->top + p->y1 - xy[1]);
}

/* Text centred at (u, v) on the page, turned by deg (counter-clockwise on the page). */
static void as_text(cairo_t *cr, const char *s, double u, double v, double deg, double size)
{
    cairo_text_extents_t e;
    cairo_save(cr);
    cairo_set_font_size(cr, size);
    cairo_text_extents(cr, s, &e);
    cairo_translate(cr, u, v);
    cairo_rotate(cr, -deg * CS_PI / 180);
    cairo_move_to(cr, -e.x_bearing - 0.5 * e.width, -e.y_bearing - 0.5 * e.height);
    cairo_show_text(cr, s);
    cairo_restore(cr);
}

/* An arrowhead at page point (u, v) pointing along (du, dv) (unit), of length a. */
static void as_arrowhead(cairo_t *cr, double u, double v, double du, double dv, double a)
{
    cairo_move_to(cr, u, v);
    cairo_line_to(cr, u - a * du + 0.45 * a * dv, v - a * dv - 0.45 * a * du);
    cairo_line_to(cr, u - a * du - 0.45 * a * dv, v - a * dv + 0.45 * a * du);
    cairo_close_path(cr);
    cairo_fill(cr);
}

static void as_draw(cairo_t *cr, const cs_cut_layout *l, double target, const as_page *pg, const double *jt,
                    int64_t nj, double W)
{
    static const double colour[2][3] = {{0.75, 0.1, 0.1}, {0.1, 0.25, 0.75}};
    double k = pg->scale;
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    /* beams: the centreline at the beam's width, lightly, then its name */
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        const double *c = colour[bm->family];
        cairo_set_source_rgba(cr, c[0], c[1], c[2], 0.35);
        cairo_set_line_width(cr, k * W);
        for (int64_t i = 0; i < bm->ncenter; ++i) {
            double u, v;
            as_to_page(pg, bm->center + 2 * i, &u, &v);
            if (i == 0) cairo_move_to(cr, u, v);
            else cairo_line_to(cr, u, v);
        }
        cairo_stroke(cr);
    }
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        const double *t = bm->to_sheet, *s = bm->labels[0].at;
        /* the name's place back in the flat design (to_sheet is a rotation and a translation) */
        double fx = t[0] * (s[0] - t[2]) + t[3] * (s[1] - t[5]), fy = t[1] * (s[0] - t[2]) + t[4] * (s[1] - t[5]);
        double turn = atan2(t[3], t[0]) * 180 / CS_PI, u, v, xy[2] = {fx, fy};
        as_to_page(pg, xy, &u, &v);
        cairo_set_source_rgb(cr, colour[bm->family][0], colour[bm->family][1], colour[bm->family][2]);
        as_text(cr, bm->label, u, v, csi_fab_upright(bm->labels[0].angle_deg - turn), k * 1.6 * W);
    }
    /* joints: a dot, the ID, the arrows */
    double open = isnan(target) ? 0 : target > cs_cut_mean_opening_angle(l) ? 1 : -1;
    for (int64_t j = 0; j < nj; ++j) {
        const double *t = jt + 8 * j, *p = t + 4;
        if ((t[0] == 0 && t[1] == 0) || (t[2] == 0 && t[3] == 0)) continue;
        /* the arms: the tangents, turned into the beam at a beam's end; turning one of the two
         * measures pi - alpha, which changes the other way */
        double fa = t[6] > 0 ? -1 : 1, fb = t[7] > 0 ? -1 : 1, a[2] = {fa * t[0], fa * t[1]}, b[2] = {fb * t[2], fb * t[3]};
        double way = open * fa * fb;
        double u, v, r = 2.2 * W;
        as_to_page(pg, p, &u, &v);
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_arc(cr, u, v, k * 0.35 * W, 0, 2 * CS_PI);
        cairo_fill(cr);
        if (way != 0) {
            /* the arc from A's tangent to B's (the opening angle), on the page (y down) */
            double aa = atan2(-a[1], a[0]), ab = atan2(-b[1], b[0]), sweep = remainder(ab - aa, 2 * CS_PI);
            cairo_set_source_rgb(cr, 0.1, 0.55, 0.1);
            cairo_set_line_width(cr, k * 0.15 * W);
            if (sweep > 0) cairo_arc(cr, u, v, k * r, aa, aa + sweep);
            else cairo_arc_negative(cr, u, v, k * r, aa, aa + sweep);
            cairo_stroke(cr);
            /* arrowheads at both ends, pointing away from the arc's middle (opening) or toward it */
            double sg = sweep > 0 ? 1 : -1;
            for (int e = 0; e < 2; ++e) {
                double ang = e ? aa + sweep : aa, dir = (e ? sg : -sg) * open; /* +: along increasing angle */
                double du = -sin(ang) * dir, dv = cos(ang) * dir;
                as_arrowhead(cr, u + k * r * cos(ang), v + k * r * sin(ang), du, dv, k * 0.8 * W);
            }
        }
        char id[24];
        snprintf(id, sizeof id, "%" PRId64, j);
        /* the ID in the widest gap between the beams, outside the arc */
        double mid = atan2(-(a[1] + b[1]), a[0] + b[0]);
        cairo_set_source_rgb(cr, 0, 0, 0);
        as_text(cr, id, u - k * 1.3 * W * cos(mid), v - k * 1.3 * W * sin(mid), 0, k * 1.1 * W);
    }
}

cs_status cs_cut_write_assembly(const cs_cut_layout *l, double target, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    size_t n = path ? strlen(path) : 0;
    int kind = n > 4 && !strcmp(path + n - 4, ".svg") ? 0 : n > 4 && !strcmp(path + n - 4, ".pdf") ? 1
             : n > 4 && !strcmp(path + n - 4, ".png")  ? 2 : -1;
    if (kind < 0)
        return cs_error_set(err, CS_ERR_INVALID, "assembly sheet '%s': use a .svg, .pdf or .png name", path ? path : "");
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY, W = 0;
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        W = fmax(W, 2 * bm->max_half_width);
        for (int64_t i = 0; i < bm->ncenter; ++i) {
            const double *p = bm->center + 2 * i;
            x0 = fmin(x0, p[0]), x1 = fmax(x1, p[0]), y0 = fmin(y0, p[1]), y1 = fmax(y1, p[1]);
        }
    }
    if (!(x1 >= x0)) x0 = y0 = 0, x1 = y1 = 1;
    if (!(W > 0)) W = 1;
    double margin = 6 * W, title = 6 * W;
    as_page pg = {x0, y1, margin, margin + title, kind == 2 ? 4 : 72 / 25.4}; /* PNG 4 px/mm; else points */
    double pw = pg.scale * (x1 - x0 + 2 * margin), ph = pg.scale * (y1 - y0 + 2 * margin + title);
    if (kind == 2 && pw * ph > 4e7) { /* at most 40 megapixels */
        double f = sqrt(4e7 / (pw * ph));
        pg.scale *= f, pw *= f, ph *= f;
    }
    int64_t nj = 0;
    double *jt = csi_fab_joint_tangents(l, &nj);
    if (!jt) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_atomic_file *af = cs_atomic_open(path, err);
    if (!af) {
        cs_free(jt);
        return err->status;
    }
    as_ctx ctx = {af, err, false};
    cairo_surface_t *sf = kind == 0   ? cairo_svg_surface_create_for_stream(as_write, &ctx, pw, ph)
                          : kind == 1 ? cairo_pdf_surface_create_for_stream(as_write, &ctx, pw, ph)
                                      : cairo_image_surface_create(CAIRO_FORMAT_RGB24, (int)ceil(pw), (int)ceil(ph));
    cairo_t *cr = cairo_create(sf);
    as_draw(cr, l, target, &pg, jt, nj, W);
    char line[160];
    double flat = cs_cut_mean_opening_angle(l) * 180 / CS_PI;
    if (isnan(target))
        snprintf(line, sizeof line, "assembly: %" PRId64 " beams, mean flat opening angle %.1f deg", l->nbeams, flat);
    else
        snprintf(line, sizeof line, "assembly: %" PRId64 " beams; deploying, the joints %s (arrows): mean opening "
                 "angle %.1f -> %.1f deg", l->nbeams, target > flat * CS_PI / 180 ? "open" : "close", flat,
                 target * 180 / CS_PI);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_text_extents_t e;
    cairo_set_font_size(cr, 1);
    cairo_text_extents(cr, line, &e);
    cairo_set_font_size(cr, fmin(pg.scale * 1.4 * W, e.x_advance > 0 ? (pw - 2 * pg.scale * margin) / e.x_advance : 1));
    cairo_move_to(cr, pg.scale * margin, pg.scale * margin);
    cairo_show_text(cr, line);
    cairo_status_t cs = cairo_status(cr);
    cairo_destroy(cr);
    if (kind == 2 && cs == CAIRO_STATUS_SUCCESS) cs = cairo_surface_write_to_png_stream(sf, as_write, &ctx);
    cairo_surface_finish(sf);
    if (cs == CAIRO_STATUS_SUCCESS) cs = cairo_surface_status(sf);
    cairo_surface_destroy(sf);
    cs_free(jt);
    if (ctx.failed || cs != CAIRO_STATUS_SUCCESS) {
        cs_atomic_abort(&af);
        if (ctx.failed) return err->status;
        return cs_error_set(err, CS_ERR_BACKEND, "%s: cairo: %s", path, cairo_status_to_string(cs));
    }
    return cs_atomic_commit(&af, err);
}
