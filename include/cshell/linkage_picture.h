/* cshell — the picture of a linkage state (PNG): every segment's centreline at the accepted state,
 * coloured by a per-vertex scalar (von Mises stress for `cshell deploy`, the deviation from a target
 * for `cshell optimize`), drawn by cs_render_polylines_png. */
#ifndef CSHELL_LINKAGE_PICTURE_H
#define CSHELL_LINKAGE_PICTURE_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/render.h"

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
