/* cshell — the planarization stage of inverse design as one call (thesis §3.6, Fig. 3.14, 3.19;
 * docs/inverse.md): a planarization (cshell/planarize.h) of a target surface with beams of a
 * given material and rectangular section, its measures before and after the solve, the flat
 * layout as a design layout, its opening angles, and the admissibility check that tells whether
 * the design can deploy onto the surface at all (what `cshell flatten` and `cshell inverse` write).
 *
 * Design note (admissibility, docs/inverse.md "Unreachable surfaces"). The layout deploys onto the
 * surface only when the planarization kept the segment lengths (largest relative deviation at
 * most CS_FLATTEN_MAX_LENGTH_DEV) and left every flat opening angle, of the joints and of the
 * design's splines, inside [CS_FLATTEN_MIN_ANGLE_DEG, 180 − CS_FLATTEN_MIN_ANGLE_DEG] with no
 * collapsed quadrilateral: near 0 and 180 degrees the quadrilaterals collapse and the design
 * optimization's minimum-angle bound binds. Too much Gaussian curvature for the grid is the usual
 * cause, named in the verdict. */
#ifndef CSHELL_FLATTEN_H
#define CSHELL_FLATTEN_H

#include "cshell/base.h"
#include "cshell/design_family.h"
#include "cshell/optimizer.h"
#include "cshell/planarize.h"
#include "cshell/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_FLATTEN_MAX_LENGTH_DEV 0.05 /* largest segment length deviation after planarization */
#define CS_FLATTEN_MIN_ANGLE_DEG 10.0  /* flat opening angles must stay in [this, 180 - this] */
#define CS_FLATTEN_BINS 18             /* opening-angle histogram bins over [0, 180) */

/* One progress line (no newline). */
typedef void (*cs_flatten_log)(void *ctx, const char *line);

/* How to flatten. */
typedef struct cs_flatten_def {
    cs_planarize_def plan;     /* default cs_planarize_def_default(); its props are set from the beams below */
    cs_opt_def opt;            /* default cs_planarize_opt_def_default() */
    double young, poisson, density; /* the beams' material (Pa, -, kg/m³); default 26e9, 0.28, 1900 (GFRP) */
    double width, thickness;   /* the beams' rectangular section (m); default 0.010, 0.0015 */
    int64_t control_points;    /* of the layout's splines per segment; default 1 */
    int64_t edges_per_segment; /* of the splines' sampling for their opening angles; default 10 */
    const char *name;          /* names the surface in lines and messages; default "surface" */
    cs_flatten_log log;        /* progress lines; default NULL (silent) */
    void *log_ctx;
    /* Optional: called after every iteration of the planarization's optimizer (as
     * cs_planarize_solve_watched); returning false stops it there (r->rep.status CS_OPT_STOPPED, the
     * later stages run on the best layout so far), e.g. to report progress and cancel an
     * interactive solve; default NULL. */
    bool (*on_iteration)(void *ctx, const cs_opt_iteration *it);
    void *iteration_ctx;
} cs_flatten_def;

/* Defaults (documented per field above). */
cs_flatten_def cs_flatten_def_default(void);

/* Where a flattening stopped. */
typedef enum cs_flatten_stage {
    CS_FLATTEN_SETUP = 0,   /* the beams or the planarization could not be built */
    CS_FLATTEN_INITIAL = 1, /* the initial layout cannot be evaluated */
    CS_FLATTEN_SOLVE = 2,   /* the optimizer failed (other than CS_OPT_ERROR, which goes on with its best point) */
    CS_FLATTEN_FINAL = 3,   /* the optimized layout cannot be evaluated */
    CS_FLATTEN_LAYOUT = 4,  /* the layout or its opening angles failed */
    CS_FLATTEN_DONE = 5
} cs_flatten_stage;

/* A flattening (caller-owned; cs_flatten_result_free). */
typedef struct cs_flatten_result {
    cs_flatten_stage stage;
    cs_planarize *p;             /* the planarization (owned) */
    double *x;                   /* the best layout (cs_planarize_nvars) */
    cs_planarize_terms t0, t1;   /* the objective's terms before and after */
    cs_planarize_metrics m0, m1; /* the measures before and after */
    cs_opt_report rep;           /* the optimizer's report */
    cs_layout layout;            /* the flat layout as a design layout */
    bool has_layout;
    cs_angle_stats angles;       /* its splines' opening angles, CS_FLATTEN_BINS bins */
    bool lengths_kept, angles_inside; /* the admissibility check (design note) */
    char verdict[400];           /* "" when admissible, else the measures that failed and the likely cause */
} cs_flatten_result;

/* Flatten s (borrowed) with def (design note); r overwritten. CS_OK with r->stage CS_FLATTEN_DONE,
 * else the failing status with r->stage saying where (CS_NOT_CONVERGED when a layout cannot be
 * evaluated); the message names def->name for the first two stages. An optimizer that stalled or
 * ended in CS_OPT_ERROR is r->rep.status, not an error. */
cs_status cs_flatten(const cs_surface *s, const cs_flatten_def *def, cs_flatten_result *r, cs_error *err);
/* Free what r holds and zero it (accepts a zeroed result). */
void cs_flatten_result_free(cs_flatten_result *r);

#ifdef __cplusplus
}
#endif
#endif
