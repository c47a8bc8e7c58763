/* What the cairo pictures share (see src/render/render_internal.h). */
#include "render/render_internal.h"

#include <math.h>

#include "cshell/io.h"

const double csi_render_ink[3] = {0.12, 0.12, 0.12};

void csi_render_rgb(cairo_t *cr, const double c[3]) { cairo_set_source_rgb(cr, c[0], c[1], c[2]); }

void csi_render_font(cairo_t *cr, double size, bool bold)
{
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
}

void csi_render_text(cairo_t *cr, double x, double y, double size, bool bold, const char *s)
{
    csi_render_font(cr, size, bold);
    cairo_move_to(cr, x, y);
    cairo_show_text(cr, s);
}

double csi_render_text_width(cairo_t *cr, const char *s)
{
    cairo_text_extents_t ext;
    cairo_text_extents(cr, s, &ext);
    return ext.x_advance;
}

double csi_render_nice_step(double span, int n)
{
    double raw = span / n, p = pow(10, floor(log10(raw))), f = raw / p;
    return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * p;
}

/* cairo's PNG encoder writes through this into the atomic file. */
typedef struct png_sink {
    cs_atomic_file *file;
    cs_error *err;
} png_sink;

static cairo_status_t png_write(void *closure, const unsigned char *data, unsigned int n)
{
    png_sink *sink = closure;
    return cs_atomic_write(sink->file, data, n, sink->err) == CS_OK ? CAIRO_STATUS_SUCCESS
                                                                    : CAIRO_STATUS_WRITE_ERROR;
}

/* A cairo failure: its own allocation failures are out of memory too. */
static cs_status cairo_failed(cairo_status_t cst, const char *path, cs_error *err)
{
    return cs_error_set(err, cst == CAIRO_STATUS_NO_MEMORY ? CS_ERR_NOMEM : CS_ERR_BACKEND, "%s: cairo: %s", path,
                        cairo_status_to_string(cst));
}

static cs_status png_save(cairo_surface_t *surface, const char *path, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    png_sink sink = {f, err};
    cairo_status_t cst = cairo_surface_write_to_png_stream(surface, png_write, &sink);
    if (cst != CAIRO_STATUS_SUCCESS) {
        cs_atomic_abort(&f);
        if (cst == CAIRO_STATUS_WRITE_ERROR && err->status != CS_OK) return err->status;
        return cairo_failed(cst, path, err);
    }
    return cs_atomic_commit(&f, err);
}

cs_status csi_render_png(const char *path, int width, int height, csi_render_draw_fn draw,
                         const void *ctx, cs_error *err)
{
    cs_error scratch; /* err may be NULL: the writer reports its status in it */
    if (!err) {
        cs_error_clear(&scratch);
        err = &scratch;
    }
    cairo_surface_t *surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
    cairo_t *cr = cairo_create(surface);
    cairo_status_t cst = cairo_status(cr);
    if (cst == CAIRO_STATUS_SUCCESS) {
        draw(cr, ctx);
        cst = cairo_status(cr);
    }
    cs_status st;
    if (cst == CAIRO_STATUS_SUCCESS) {
        cairo_surface_flush(surface);
        st = png_save(surface, path, err);
    } else {
        st = cairo_failed(cst, path, err);
    }
    cairo_destroy(cr);
    cairo_surface_destroy(surface);
    return st;
}
