/* cshell — the picture of a linkage state (PNG): every segment's centreline at the accepted state,
 * coloured by a per-vertex scalar (von Mises stress for `cshell deploy`, the deviation from a target
 * for `cshell optimize`), drawn by cs_render_polylines_png: with a section, as shaded tubes of its
 * width drawn back to front, with a scale bar and the extents (cshell/render.h "Depth cues"). A
 * state whose values stay below scalar_floor (a flat, stress-free layout) gets no colour bar, whose
 * labels would only show round-off. */
#ifndef CSHELL_LINKAGE_PICTURE_H
#define CSHELL_LINKAGE_PICTURE_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/render.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What to draw besides the linkage. */
typedef struct cs_linkage_picture_def {
    const char *title, *subtitle; /* NULL = none */
    const char *scalar_label;     /* colour bar caption; default "von Mises stress (MPa)" */
    double scalar_unit;           /* labels show value / unit; default 1e6 */
    double scalar_min;            /* colour range from scalar_min (default 0) ... */
    double scalar_floor;          /* ... to max(data maximum, scalar_floor): a state with (nearly) no
                                     data keeps a fixed range instead of a noisy one; default 1e3 */
    bool top;                     /* seen from above instead of the isometric view; default false */
    const double *ghost;          /* optional rod states of every segment (cs_rod_nvars of each, segment
                                     by segment, e.g. cs_linkage_segment_state of an earlier state:
                                     the undeformed shell), drawn thin and grey underneath; default NULL */
    double scalar_max;            /* > 0: the top of the colour range, fixed (e.g. the yield stress;
                                     larger values in the top colour); default 0 = the data's */
    int views;                    /* 1 (default) or 3: the sheet of top, front and isometric views */
    const cs_section *section;    /* borrowed: beams drawn as tubes of its width (the outline's extent
                                     along d1); NULL (default) = lines of 3 px */
} cs_linkage_picture_def;

/* Defaults (documented per field). */
cs_linkage_picture_def cs_linkage_picture_def_default(void);
/* The picture of lk's accepted state with values per rod vertex (cs_linkage_von_mises_count
 * entries, segment by segment as cs_linkage_von_mises orders them), written atomically. */
cs_status cs_linkage_picture_png(const char *path, const cs_linkage *lk, const double *values,
                                 const cs_linkage_picture_def *def, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
