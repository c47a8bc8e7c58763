/* What the cairo pictures of render/ share (picture.c, plot.c): ink and fonts, text measuring,
 * 1-2-5 tick spacing, and the PNG output through the atomic writer of cshell/io.h. */
#ifndef CS_RENDER_INTERNAL_H
#define CS_RENDER_INTERNAL_H

#include <cairo/cairo.h> /* the build adds no -I for cairo */

#include "cshell/base.h"

/* Colour of text, frames and symbols (near black). */
extern const double csi_render_ink[3];

/* Set the source colour to RGB c. */
void csi_render_rgb(cairo_t *cr, const double c[3]);
/* Select the sans-serif face at size px, bold or not. */
void csi_render_font(cairo_t *cr, double size, bool bold);
/* Show s with its baseline starting at (x, y) in that font. */
void csi_render_text(cairo_t *cr, double x, double y, double size, bool bold, const char *s);
/* Advance width of s in the current font (px). */
double csi_render_text_width(cairo_t *cr, const char *s);
/* Tick spacing 1, 2 or 5 times a power of ten giving about n ticks over span (> 0, finite). */
double csi_render_nice_step(double span, int n);

/* Draws a whole picture onto cr (ctx: what to draw, with the picture's size). */
typedef void (*csi_render_draw_fn)(cairo_t *cr, const void *ctx);
/* Draw a width x height RGB picture with draw(cr, ctx) and write it to path as a PNG,
 * atomically: CS_ERR_NOMEM when cairo runs out of memory, CS_ERR_BACKEND on other cairo
 * failures, the writer's status (CS_ERR_IO, CS_ERR_NOMEM) when writing fails (err may be NULL). */
cs_status csi_render_png(const char *path, int width, int height, csi_render_draw_fn draw,
                         const void *ctx, cs_error *err);

#endif
