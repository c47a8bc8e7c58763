/* Axis ticks of the charts of src/render/plot.c, shared with its tests. */
#ifndef CS_PLOT_INTERNAL_H
#define CS_PLOT_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>

#define CSI_PLOT_MAX_MAJOR 32  /* labelled ticks of one axis, at most */
#define CSI_PLOT_MAX_MINOR 128 /* unlabelled ticks of one axis, at most */

/* An axis: its limits and ticks in axis coordinates (the value on a linear axis, log10 of the
 * value on a log axis), so that the position of coordinate c is (c - lo) / (hi - lo). */
typedef struct csi_plot_axis {
    bool log;
    double lo, hi; /* limits, lo < hi, both finite; they cover the data range */
    double step;   /* spacing of the labelled ticks (decades on a log axis) */
    int nmajor, nminor;
    double major[CSI_PLOT_MAX_MAJOR]; /* labelled ticks in [lo, hi], increasing */
    double minor[CSI_PLOT_MAX_MINOR]; /* log axis: log10 of 2..9 times each decade, when the
                                         labelled ticks are one decade apart; linear: none */
} csi_plot_axis;

/* Axis for data values in [lo, hi] (both > 0 on a log axis): limits at round values around them,
 * about 5 labelled ticks (1, 2 or 5 times a power of ten apart; on a log axis every decade, or
 * every 2, 5, 10, ... decades over a wide range). A single value is given a range around it; no
 * data (lo > hi or either not finite) gives [0, 1], on a log axis [1, 10]. */
void csi_plot_ticks(double lo, double hi, bool log_axis, csi_plot_axis *axis);
/* Label of the tick at axis coordinate c ("0.2", "1e-05", "1000"). */
void csi_plot_tick_label(const csi_plot_axis *axis, double c, char *buf, size_t size);

#endif
