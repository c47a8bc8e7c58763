/* Cut files of a layout's sheets: SVG with glyph outlines (cairo's text-to-path), DXF R12 with a
 * single-stroke engraving font, the beam list and the assembly list (include/cshell/fab.h,
 * docs/formats.md "Cut files"). */
#include <cairo/cairo.h> /* the build adds no -I for cairo */
#include <ctype.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "fab_internal.h"
#include "io/dxf_write.h"

static const char *const wr_family_name[2] = {"A", "B"};
/* Text height of the DXF sheet-thickness note (mm). */
#define WR_NOTE_HEIGHT 5.0

cs_cut_style cs_cut_style_default(void)
{
    return (cs_cut_style){.cut = "#ff0000", .engrave = "#0000ff", .score = "#00a000", .hairline = 0.025,
                          .preview_width = 0.3, .score_centerlines = false};
}

static bool wr_hex(const char *s, size_t n)
{
    if (n != 7 || s[0] != '#') return false;
    for (size_t i = 1; i < 7; ++i)
        if (!isxdigit((unsigned char)s[i])) return false;
    return true;
}

cs_status cs_cut_style_parse_colors(cs_cut_style *st, const char *text, cs_error *err)
{
    for (const char *p = text; p && *p;) {
        const char *end = strchr(p, ','), *eq = strchr(p, '=');
        size_t n = end ? (size_t)(end - p) : strlen(p);
        if (!eq || eq >= p + n)
            return cs_error_set(err, CS_ERR_INVALID, "'%.*s': expected KIND=#rrggbb (KIND cut, engrave or score)", (int)n, p);
        size_t k = (size_t)(eq - p);
        char *dst = k == 3 && !strncmp(p, "cut", 3)       ? st->cut
                    : k == 7 && !strncmp(p, "engrave", 7) ? st->engrave
                    : k == 5 && !strncmp(p, "score", 5)   ? st->score
                                                          : NULL;
        if (!dst) return cs_error_set(err, CS_ERR_INVALID, "'%.*s': unknown kind (cut, engrave or score)", (int)k, p);
        if (!wr_hex(eq + 1, n - k - 1))
            return cs_error_set(err, CS_ERR_INVALID, "'%.*s': the colour must be #rrggbb", (int)n, p);
        memcpy(dst, eq + 1, 7), dst[7] = 0;
        for (char *c = dst + 1; *c; ++c) *c = (char)tolower((unsigned char)*c);
        p = end ? end + 1 : NULL;
    }
    return CS_OK;
}

int cs_cut_dxf_colour(const char *hex)
{
    static const int aci[7][3] = {{255, 0, 0}, {255, 255, 0}, {0, 255, 0}, {0, 255, 255},
                                  {0, 0, 255}, {255, 0, 255}, {255, 255, 255}};
    unsigned r = 0, g = 0, b = 0;
    if (!hex || sscanf(hex, "#%2x%2x%2x", &r, &g, &b) != 3) return 7;
    int best = 7;
    double dmin = INFINITY;
    for (int k = 0; k < 7; ++k) {
        double d = pow((double)r - aci[k][0], 2) + pow((double)g - aci[k][1], 2) + pow((double)b - aci[k][2], 2);
        if (d < dmin) dmin = d, best = k + 1;
    }
    return best;
}

double csi_fab_upright(double deg)
{
    deg = fmod(deg, 360);
    if (deg > 180) deg -= 360;
    if (deg <= -180) deg += 360;
    if (deg > 90) deg -= 180;
    if (deg <= -90) deg += 180;
    return deg;
}

static cs_cut_label wr_upright_label(const cs_cut_label *lb)
{
    cs_cut_label u = *lb;
    u.angle_deg = csi_fab_upright(lb->angle_deg);
    return u;
}

/* ---------------------------------------------------------------------------------- */
/* SVG */

typedef struct wr_font {
    cairo_surface_t *surface;
    cairo_t *cr;
    double cap; /* cap height of a 1-unit font */
} wr_font;

#define WR_FONT_SIZE 100.0 /* outlines are taken at this size (unhinted), then scaled */

static bool wr_font_open(wr_font *f)
{
    f->surface = cairo_image_surface_create(CAIRO_FORMAT_A8, 1, 1);
    f->cr = cairo_create(f->surface);
    if (cairo_status(f->cr) != CAIRO_STATUS_SUCCESS) return false;
    cairo_font_options_t *o = cairo_font_options_create();
    cairo_font_options_set_hint_style(o, CAIRO_HINT_STYLE_NONE);
    cairo_font_options_set_hint_metrics(o, CAIRO_HINT_METRICS_OFF);
    cairo_set_font_options(f->cr, o);
    cairo_font_options_destroy(o);
    cairo_select_font_face(f->cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(f->cr, WR_FONT_SIZE);
    cairo_text_extents_t e;
    cairo_text_extents(f->cr, "H", &e);
    f->cap = -e.y_bearing / WR_FONT_SIZE;
    return cairo_status(f->cr) == CAIRO_STATUS_SUCCESS && f->cap > 0;
}

static void wr_font_close(wr_font *f)
{
    if (f->cr) cairo_destroy(f->cr);
    if (f->surface) cairo_surface_destroy(f->surface);
}

/* The glyph outlines of a label as SVG path data (sheet coordinates, y up). */
static void wr_svg_glyphs(cs_atomic_file *af, cs_error *err, wr_font *f, const cs_cut_label *lb, const char *id)
{
    cs_cut_label u = wr_upright_label(lb);
    double k = u.height / (f->cap * WR_FONT_SIZE), a = u.angle_deg * CS_PI / 180, c = cos(a), s = sin(a);
    cairo_text_extents_t e;
    cairo_new_path(f->cr);
    cairo_text_extents(f->cr, u.text, &e);
    cairo_move_to(f->cr, -e.x_bearing - 0.5 * e.width, 0.5 * f->cap * WR_FONT_SIZE);
    cairo_text_path(f->cr, u.text);
    cairo_path_t *path = cairo_copy_path(f->cr);
    cairo_new_path(f->cr);
    if (!path || path->status != CAIRO_STATUS_SUCCESS) {
        if (path) cairo_path_destroy(path);
        return;
    }
    cs_atomic_printf(af, err, "<path id=\"%s\" d=\"", id);
    static const char *const op[4] = {"M", "L", "C", "Z"};
    for (int i = 0; i < path->num_data; i += path->data[i].header.length) {
        const cairo_path_data_t *d = &path->data[i];
        cs_atomic_printf(af, err, "%s%s", i ? " " : "", op[d->header.type]);
        for (int j = 1; j < d->header.length; ++j) {
            double x = k * d[j].point.x, y = -k * d[j].point.y; /* cairo's y down to the sheet's y up */
            cs_atomic_printf(af, err, " %.4f,%.4f", u.at[0] + c * x - s * y, u.at[1] + s * x + c * y);
        }
    }
    cs_atomic_printf(af, err, "\"/>\n");
    cairo_path_destroy(path);
}

static void wr_svg_layer(cs_atomic_file *af, cs_error *err, const char *name, const char *paint)
{
    cs_atomic_printf(af, err, "<g id=\"%s\" inkscape:label=\"%s\" inkscape:groupmode=\"layer\" %s>\n", name, name, paint);
}

static void wr_svg_polyline(cs_atomic_file *af, cs_error *err, const double *xy, int64_t n, bool closed)
{
    cs_atomic_printf(af, err, "d=\"M");
    for (int64_t i = 0; i < n; ++i) cs_atomic_printf(af, err, "%s%.4f,%.4f", i == 0 ? " " : " L", xy[2 * i], xy[2 * i + 1]);
    cs_atomic_printf(af, err, closed ? " Z\"" : "\"");
}

/* Centreline of a beam in sheet coordinates (caller frees). */
static double *wr_center_on_sheet(const cs_cut_beam *b)
{
    double *xy = cs_malloc(sizeof(double) * 2 * (size_t)(b->ncenter ? b->ncenter : 1));
    if (!xy) return NULL;
    const double *t = b->to_sheet;
    for (int64_t i = 0; i < b->ncenter; ++i) {
        double x = b->center[2 * i], y = b->center[2 * i + 1];
        xy[2 * i] = t[0] * x + t[1] * y + t[2], xy[2 * i + 1] = t[3] * x + t[4] * y + t[5];
    }
    return xy;
}

/* A writer of one sheet's file, the sheet's thickness t (mm; 0: not stated) checked. */
typedef cs_status (*wr_sheet_fn)(const cs_cut_layout *l, int64_t sheet, double t, const cs_cut_style *sty,
                                 const char *path, cs_error *err);

/* The thickness of the sheet's stock plate into *t (mm; 0: not stated): its sheet_thickness, or
 * without one its first beam's. CS_ERR_INVALID naming a beam of another: the packing gives every
 * thickness sheets of its own (cshell/fab.h design note, Packing), a sheet of two would be a bug. */
static cs_status wr_sheet_thickness(const cs_cut_layout *l, int64_t sheet, double *t, cs_error *err)
{
    const cs_cut_beam *first = NULL;
    *t = l->sheet_thickness ? l->sheet_thickness[sheet] : 0;
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        if (bm->sheet != sheet) continue;
        if (!first && !l->sheet_thickness) *t = bm->thickness;
        if (!first) first = bm;
        if (bm->thickness == *t) continue;
        char ref[40] = "the sheet";
        if (!l->sheet_thickness) snprintf(ref, sizeof ref, "beam %s", first->label);
        /* %.17g: two values that differ print differently */
        return cs_error_set(err, CS_ERR_INVALID, "layout: sheet %" PRId64 ": beam %s is %.17g mm thick, %s %.17g mm: "
                            "one sheet thickness per sheet", sheet + 1, bm->label, bm->thickness, ref, *t);
    }
    return CS_OK;
}

/* One sheet's file by fn, after the checks the writers share (err and sty never NULL in fn). */
static cs_status wr_sheet(wr_sheet_fn fn, const cs_cut_layout *l, int64_t sheet, const cs_cut_style *sty,
                          const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!l || sheet < 0 || sheet >= (l->nsheets ? l->nsheets : 1))
        return cs_error_set(err, CS_ERR_INVALID, "layout: no sheet %" PRId64, sheet + 1);
    double t = 0;
    cs_status st = wr_sheet_thickness(l, sheet, &t, err);
    if (st != CS_OK) return st;
    cs_cut_style dflt = cs_cut_style_default();
    return fn(l, sheet, t, sty ? sty : &dflt, path, err);
}

/* The note of the sheet thickness t (mm) into buf ("sheet thickness 3 mm"); false when t states none.
 * %.6g: a micrometre up to a metre, for reading (the kit's parts.csv has every digit). */
static bool wr_thickness_note(double t, char *buf, size_t size)
{
    if (!(t > 0)) return false;
    snprintf(buf, size, "sheet thickness %.6g mm", t);
    return true;
}

static cs_status wr_svg_sheet(const cs_cut_layout *l, int64_t sheet, double t, const cs_cut_style *sty,
                              const char *path, cs_error *err)
{
    wr_font font = {0};
    if (!wr_font_open(&font)) {
        wr_font_close(&font);
        return cs_error_set(err, CS_ERR_BACKEND, "layout: cairo has no usable sans-serif font for the labels");
    }
    cs_atomic_file *af = cs_atomic_open(path, err);
    if (!af) {
        wr_font_close(&font);
        return err->status;
    }
    double W = l->width, H = l->height;
    cs_atomic_printf(af, err,
                     "<?xml version=\"1.0\" encoding=\"UTF-8\" standalone=\"no\"?>\n"
                     "<!-- cshell layout: sheet %" PRId64 " of %" PRId64 ", millimetres (1 user unit = 1 mm), "
                     "coordinates x right, y up from the sheet's lower left corner (group sheet_%" PRId64 " flips "
                     "them); layers cut, engrave, score -->\n"
                     "<svg xmlns=\"http://www.w3.org/2000/svg\" "
                     "xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" version=\"1.1\" "
                     "width=\"%.4fmm\" height=\"%.4fmm\" viewBox=\"0 0 %.4f %.4f\">\n",
                     sheet + 1, l->nsheets ? l->nsheets : 1, sheet + 1, W, H, W, H);
    if (sty->preview_width > 0)
        cs_atomic_printf(af, err, "<style>@media screen { .cs-line { stroke-width: %.4f; } }</style>\n",
                         sty->preview_width);
    char note[64];
    if (wr_thickness_note(t, note, sizeof note)) cs_atomic_printf(af, err, "<desc id=\"sheet_thickness\">%s</desc>\n", note);
    cs_atomic_printf(af, err,
                     "<g id=\"sheet_%" PRId64 "\" inkscape:label=\"sheet_%" PRId64 "\" inkscape:groupmode=\"layer\" "
                     "transform=\"matrix(1 0 0 -1 0 %.4f)\">\n", sheet + 1, sheet + 1, H);
    char paint[128];
    snprintf(paint, sizeof paint, "class=\"cs-line\" fill=\"none\" stroke=\"%s\" stroke-width=\"%.4f\"", sty->cut,
             sty->hairline);
    wr_svg_layer(af, err, "cut", paint);
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        if (bm->sheet != sheet) continue;
        cs_atomic_printf(af, err, "<g id=\"beam_%s\">\n<path id=\"outline_%s\" ", bm->label, bm->label);
        wr_svg_polyline(af, err, bm->outline, bm->npoints, true);
        cs_atomic_printf(af, err, "/>\n");
        if (bm->ninner > 0) { /* a ring: its inner loop, a second closed path */
            cs_atomic_printf(af, err, "<path id=\"inner_%s\" ", bm->label);
            wr_svg_polyline(af, err, bm->inner, bm->ninner, true);
            cs_atomic_printf(af, err, "/>\n");
        }
        for (int64_t k = 0; k < bm->nholes; ++k) {
            char id[64]; /* a kit piece not tied to a joint has joint ID -1 */
            if (bm->joint_id[k] >= 0) snprintf(id, sizeof id, "joint_%" PRId64 "_%s", bm->joint_id[k], bm->label);
            else snprintf(id, sizeof id, "hole_%" PRId64 "_%s", k + 1, bm->label);
            cs_atomic_printf(af, err, "<circle id=\"%s\" cx=\"%.4f\" cy=\"%.4f\" r=\"%.4f\"/>\n", id,
                             bm->holes[2 * k], bm->holes[2 * k + 1], 0.5 * l->hole_diameter);
        }
        cs_atomic_printf(af, err, "</g>\n");
    }
    cs_atomic_printf(af, err, "</g>\n");
    snprintf(paint, sizeof paint, "fill=\"%s\" stroke=\"none\"", sty->engrave);
    wr_svg_layer(af, err, "engrave", paint);
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        if (bm->sheet != sheet) continue;
        for (int64_t k = 0; k < bm->nlabels; ++k) {
            char id[64];
            if (k == 0) snprintf(id, sizeof id, "label_%s", bm->label);
            else snprintf(id, sizeof id, "label_%s_joint_%s", bm->label, bm->labels[k].text);
            wr_svg_glyphs(af, err, &font, &bm->labels[k], id);
        }
    }
    cs_atomic_printf(af, err, "</g>\n");
    snprintf(paint, sizeof paint, "class=\"cs-line\" fill=\"none\" stroke=\"%s\" stroke-width=\"%.4f\"", sty->score,
             sty->hairline);
    wr_svg_layer(af, err, "score", paint);
    bool nomem = false;
    for (int64_t b = 0; b < l->nbeams && sty->score_centerlines && !nomem; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        if (bm->sheet != sheet) continue;
        double *xy = wr_center_on_sheet(bm);
        if (!xy) {
            nomem = true;
            break;
        }
        cs_atomic_printf(af, err, "<path id=\"centerline_%s\" ", bm->label);
        wr_svg_polyline(af, err, xy, bm->ncenter, false);
        cs_atomic_printf(af, err, "/>\n");
        cs_free(xy);
    }
    cs_atomic_printf(af, err, "</g>\n</g>\n</svg>\n");
    wr_font_close(&font);
    if (nomem) {
        cs_atomic_abort(&af);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    return cs_atomic_commit(&af, err);
}

cs_status cs_cut_write_svg_sheet(const cs_cut_layout *l, int64_t sheet, const cs_cut_style *sty, const char *path,
                                 cs_error *err)
{
    return wr_sheet(wr_svg_sheet, l, sheet, sty, path, err);
}

cs_status cs_cut_write_svg(const cs_cut_layout *l, const char *path, cs_error *err)
{
    return cs_cut_write_svg_sheet(l, 0, NULL, path, err);
}

/* ---------------------------------------------------------------------------------- */
/* DXF */

typedef struct wr_dxf_ctx {
    cs_atomic_file *af;
    cs_error *err;
} wr_dxf_ctx;

static bool wr_dxf_stroke(void *ctx, const double *xy, int n)
{
    wr_dxf_ctx *c = ctx;
    csi_dxf_polyline(c->af, c->err, "ENGRAVE", xy, n, 2, false);
    return true;
}

static cs_status wr_dxf_sheet(const cs_cut_layout *l, int64_t sheet, double t, const cs_cut_style *sty,
                              const char *path, cs_error *err)
{
    cs_atomic_file *af = cs_atomic_open(path, err);
    if (!af) return err->status;
    char comment[160];
    snprintf(comment, sizeof comment, "cshell layout: sheet %" PRId64 " of %" PRId64 ", millimetres, x right, y up "
             "from the sheet's lower left corner", sheet + 1, l->nsheets ? l->nsheets : 1);
    const double lo[3] = {0, 0, 0}, hi[3] = {l->width, l->height, 0};
    char note[64];
    bool noted = wr_thickness_note(t, note, sizeof note);
    csi_dxf_begin(af, err, comment, 4, lo, hi, noted ? 5 : 4);
    csi_dxf_layer(af, err, "0", 7);
    csi_dxf_layer(af, err, "CUT", cs_cut_dxf_colour(sty->cut));
    csi_dxf_layer(af, err, "ENGRAVE", cs_cut_dxf_colour(sty->engrave));
    csi_dxf_layer(af, err, "SCORE", cs_cut_dxf_colour(sty->score));
    if (noted) csi_dxf_layer(af, err, "NOTE", 7);
    csi_dxf_entities(af, err);
    /* above the sheet's top edge, off the bed: no piece under it, nothing the laser would cut */
    const double at[2] = {0, l->height + WR_NOTE_HEIGHT};
    if (noted) csi_dxf_text(af, err, "NOTE", at, WR_NOTE_HEIGHT, note);
    wr_dxf_ctx ctx = {af, err};
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        if (bm->sheet != sheet) continue;
        csi_dxf_polyline(af, err, "CUT", bm->outline, bm->npoints, 2, true);
        if (bm->ninner > 0) csi_dxf_polyline(af, err, "CUT", bm->inner, bm->ninner, 2, true); /* a ring's inner loop */
        for (int64_t k = 0; k < bm->nholes; ++k)
            cs_atomic_printf(af, err, "0\nCIRCLE\n8\nCUT\n10\n%.4f\n20\n%.4f\n30\n0.0\n40\n%.4f\n", bm->holes[2 * k],
                             bm->holes[2 * k + 1], 0.5 * l->hole_diameter);
        for (int64_t k = 0; k < bm->nlabels; ++k) {
            cs_cut_label u = wr_upright_label(&bm->labels[k]);
            csi_fab_stroke_text(&u, wr_dxf_stroke, &ctx);
        }
        if (sty->score_centerlines) {
            double *xy = wr_center_on_sheet(bm);
            if (!xy) {
                cs_atomic_abort(&af);
                return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
            }
            csi_dxf_polyline(af, err, "SCORE", xy, bm->ncenter, 2, false);
            cs_free(xy);
        }
    }
    csi_dxf_end(af, err);
    return cs_atomic_commit(&af, err);
}

cs_status cs_cut_write_dxf_sheet(const cs_cut_layout *l, int64_t sheet, const cs_cut_style *sty, const char *path,
                                 cs_error *err)
{
    return wr_sheet(wr_dxf_sheet, l, sheet, sty, path, err);
}

cs_status cs_cut_write_dxf(const cs_cut_layout *l, const char *path, cs_error *err)
{
    return cs_cut_write_dxf_sheet(l, 0, NULL, path, err);
}

/* ---------------------------------------------------------------------------------- */
/* Lists */

cs_status cs_cut_write_csv(const cs_cut_layout *l, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    cs_atomic_file *af = cs_atomic_open(path, err);
    if (!af) return err->status;
    cs_atomic_printf(af, err, "beam,label,family,sheet,length_mm,holes,xmin_mm,ymin_mm,xmax_mm,ymax_mm\n");
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        cs_atomic_printf(af, err, "%" PRId64 ",%s,%s,%" PRId64 ",%.3f,%" PRId64 ",%.3f,%.3f,%.3f,%.3f\n", bm->curve,
                         bm->label, wr_family_name[bm->family], bm->sheet + 1, bm->length, bm->nholes, bm->bbox[0],
                         bm->bbox[1], bm->bbox[2], bm->bbox[3]);
    }
    return cs_atomic_commit(&af, err);
}

cs_status cs_cut_write_assembly_list(const cs_cut_layout *l, const char *path, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    cs_atomic_file *af = cs_atomic_open(path, err);
    if (!af) return err->status;
    cs_atomic_printf(af, err, "beam,label,family,hole,joint,s_mm,x_mm,y_mm\n");
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        for (int64_t k = 0; k < bm->njoints; ++k)
            cs_atomic_printf(af, err, "%" PRId64 ",%s,%s,%" PRId64 ",%" PRId64 ",%.3f,%.3f,%.3f\n", bm->curve, bm->label,
                             wr_family_name[bm->family], k + 1, bm->joint_id[k], bm->joint_s[k],
                             bm->joint_flat[2 * k], bm->joint_flat[2 * k + 1]);
    }
    return cs_atomic_commit(&af, err);
}
