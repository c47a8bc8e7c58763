/* cshell — charts (PNG with cairo) of series y(x), such as convergence histories.
 *
 * Design note: a chart is a set of borrowed series drawn as lines over shared axes, with tick
 * labels at round values (1, 2 or 5 times a power of ten on a linear axis, decades with
 * minor ticks at 2..9 on a log axis), a legend of the labelled series, a title and axis labels.
 * Points that cannot be drawn (a non-finite x or y, y <= 0 on a log axis) are skipped and break
 * the line there; a chart with no point to draw is an empty frame, still written. Series with
 * few points (<= 50) get a marker at each point; a points-only series gets rings and no line (to
 * flag points of another series). Several charts may be stacked in one picture (panels sharing
 * the width, e.g. quantities of different units over the same abscissa). The first use is the objective history of
 * design optimization (J and its terms per iteration, thesis eq. 3.2); the PNG is written
 * through the atomic writer of cshell/io.h, with the colour map of cshell/render.h as the
 * automatic palette. */
#ifndef CSHELL_PLOT_H
#define CSHELL_PLOT_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One series (arrays borrowed). */
typedef struct cs_plot_series {
    const char *label; /* legend entry; NULL = none */
    int64_t count;     /* points */
    const double *x;   /* count abscissae */
    const double *y;   /* count ordinates; non-finite y points are skipped (a gap) */
    double color[3];   /* RGB in [0, 1]; all negative = automatic palette */
    bool points_only;  /* markers (larger rings) at the points and no line, e.g. flagged steps;
                          default false (a line, with markers when it has few points) */
} cs_plot_series;

/* Chart options. */
typedef struct cs_plot_def {
    int width, height;                /* pixels, each in [100, 10000]; default 1000 x 600 */
    const char *title, *xlabel, *ylabel; /* NULL = none (the default) */
    bool log_y;                       /* log10 y axis: non-positive values skipped; default false */
} cs_plot_def;

/* Default options (1000 x 600, linear axes, no title or axis labels). */
cs_plot_def cs_plot_def_default(void);
/* One chart of a stacked picture: its series (borrowed) and options (title, labels, log_y; its
 * width and height are ignored). */
typedef struct cs_plot_panel {
    const cs_plot_series *series;
    int nseries;
    cs_plot_def def;
} cs_plot_panel;

/* Draw nseries series into a PNG file, written atomically (def NULL = defaults). */
cs_status cs_plot_png(const char *path, const cs_plot_series *series, int nseries,
                      const cs_plot_def *def, cs_error *err);

/* Draw npanels charts stacked top to bottom, each over the full width and an equal share of
 * height, into one PNG of width x height pixels (each panel at least 100 px high), atomically. */
cs_status cs_plot_panels_png(const char *path, const cs_plot_panel *panels, int npanels, int width, int height,
                             cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
