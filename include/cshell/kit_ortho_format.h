/* cshell — orthogonal-grid files ("cshell.ortho/1", docs/formats.md): a surface file, the number of
 * isolines, and the lamellas' material and section, read into the definition of an orthogonal
 * gridshell (cshell/kit_ortho.h).
 *
 * Design note. The reader is strict like the other formats: unknown keys are errors and every
 * problem is one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for syntax, types, missing or
 * unknown keys; CS_ERR_INVALID for values). "materials" and "sections" are the scenario's objects
 * (the same readers, src/io/material_section.c); the section's v axis (its "height") lies along d2,
 * the surface normal, and must be its strong axis. The surface is a cshell.surface/1 file named
 * relative to the directory of the orthogonal-grid file (or absolute); its own problems keep its
 * name. */
#ifndef CSHELL_KIT_ORTHO_FORMAT_H
#define CSHELL_KIT_ORTHO_FORMAT_H

#include "cshell/base.h"
#include "cshell/kit_ortho.h"
#include "cshell/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_ORTHO_FORMAT "cshell.ortho/1"

typedef struct cs_ortho_file cs_ortho_file;

/* Read and check a cshell.ortho/1 file and its surface (CS_ERR_IO when one cannot be read). */
cs_ortho_file *cs_ortho_file_load(const char *path, cs_error *err);
/* Same from text; source names it in messages and its directory is where a relative surface path
 * starts. */
cs_ortho_file *cs_ortho_file_parse(const char *text, const char *source, cs_error *err);
/* Free and null. */
void cs_ortho_file_destroy(cs_ortho_file **f);
/* The surface (owned by f). */
const cs_surface *cs_ortho_file_surface(const cs_ortho_file *f);
/* The grid's definition: cs_kit_ortho_def_default() with the file's isolines, edges per segment
 * and edge properties. */
cs_kit_ortho_def cs_ortho_file_def(const cs_ortho_file *f);
/* The file's "name", or NULL. */
const char *cs_ortho_file_name(const cs_ortho_file *f);
/* The lamellas' height (m): their section's extent along v, normal to the surface (the in-plane
 * width of the pieces cut from a sheet, cs_cut_build_pieces). */
double cs_ortho_file_lamella_height(const cs_ortho_file *f);
/* The lamellas' thickness (m): their section's extent along u (the sheet's thickness). */
double cs_ortho_file_lamella_thickness(const cs_ortho_file *f);
/* Whether the text of a JSON file at path declares "format": "cshell.ortho/1" (false when it cannot
 * be read or parsed: the caller's own reader then reports the problem). */
bool cs_ortho_file_is(const char *path);

#ifdef __cplusplus
}
#endif
#endif
