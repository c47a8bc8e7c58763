/* cshell — surface files ("cshell.surface/1", docs/formats.md): a B-spline patch (cshell/surface.h)
 * read and written as JSON.
 *
 * Design note. The reader is strict like the other formats: unknown keys are errors and every
 * problem is one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for syntax, types, missing
 * or unknown keys and wrong array lengths; CS_ERR_INVALID for values: degrees, knots, coordinates,
 * weights), e.g. "dome.json: knots_u[4]: 0.25 is below the knot before it (0.5)". The patch's own
 * check (the same one cs_surface_create makes) names the field, so the reader and the library
 * accept exactly the same patches. The writer lays out one row of control points per line,
 * numbers %.17g (a written patch reads back bitwise), and checks its text with the reader before
 * writing it atomically. */
#ifndef CSHELL_SURFACE_FORMAT_H
#define CSHELL_SURFACE_FORMAT_H

#include "cshell/base.h"
#include "cshell/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_SURFACE_FORMAT "cshell.surface/1"

/* Read and check a cshell.surface/1 file (CS_ERR_IO when it cannot be read). NULL on error. */
cs_surface *cs_surface_load(const char *path, cs_error *err);
/* Same from text; source names it in messages. */
cs_surface *cs_surface_parse(const char *text, const char *source, cs_error *err);
/* The cshell.surface/1 text of s (cs_free() it) with an optional name and description (NULL: left out). */
char *cs_surface_format_text(const cs_surface *s, const char *name, const char *description, cs_error *err);
/* Format s, check the text with the reader and write it atomically to path. */
cs_status cs_surface_write(const cs_surface *s, const char *name, const char *description, const char *path,
                           cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
