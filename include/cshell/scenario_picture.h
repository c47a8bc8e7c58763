/* cshell — the picture of a solved rod scenario (PNG): rest shapes in grey, ticks along the
 * deformed rods' d1 showing how the sections turn, deformed shapes coloured by von Mises
 * stress, supports and loads marked, the vertex that moved farthest from its rest position
 * ringed and labelled with that displacement (mm), a scale bar and the extents (docs/formats.md).
 * Drawn by cs_render_polylines_png. */
#ifndef CSHELL_SCENARIO_PICTURE_H
#define CSHELL_SCENARIO_PICTURE_H

#include "cshell/base.h"
#include "cshell/render.h"
#include "cshell/scenario.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Picture of scenario s solved into r (def NULL = cs_render_def_default()), written
 * atomically. */
cs_status cs_scenario_picture_png(const cs_scenario_def *s, const cs_scenario_result *r,
                                  const char *path, const cs_render_def *def, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
