/* cshell — kit files: the "cshell.kit/1" JSON format (docs/formats.md "Kit") that `cshell kit`
 * writes, read back for the projection of new designs onto an existing kit (thesis §5.8,
 * docs/kit.md "Projection onto an existing kit").
 *
 * Design note. Like the other readers, a file is read strictly: unknown keys are errors and every
 * problem is one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for syntax, types, missing or
 * unknown keys; CS_ERR_INVALID for values). Parts are what the projection needs: linear parts two
 * positive lengths with the shorter first (the projection's canonical form, cshell/kit.h), end
 * parts one positive length, angular parts one unsigned angle in [0°, 180°]. `designs` (the
 * designs the kit was made for) is optional; when present, every element's part must exist and
 * every part's `count` must equal the elements that use it. */
#ifndef CSHELL_KIT_FORMAT_H
#define CSHELL_KIT_FORMAT_H

#include "cshell/base.h"
#include "cshell/kit.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_KIT_FORMAT "cshell.kit/1"

/* A loaded kit file. */
typedef struct cs_kit_file cs_kit_file;

/* Read, parse and validate a cshell.kit/1 file (CS_ERR_IO when it cannot be read). */
cs_kit_file *cs_kit_file_load(const char *path, cs_error *err);
/* Same from text; source names it in messages. */
cs_kit_file *cs_kit_file_parse(const char *text, const char *source, cs_error *err);
/* Free and null. */
void cs_kit_file_destroy(cs_kit_file **f);

/* Parts of a kind in the file. */
int64_t cs_kit_file_nparts(const cs_kit_file *f, cs_kit_kind kind);
/* The parts of a kind (nparts × cs_kit_kind_size values: lengths in m, angles in rad; owned by f). */
const double *cs_kit_file_parts(const cs_kit_file *f, cs_kit_kind kind);
/* The parts of a kind as the file writes them (lengths in m, angles in degrees; owned by f), so that
 * a kit written again keeps its numbers to the last digit. */
const double *cs_kit_file_written(const cs_kit_file *f, cs_kit_kind kind);
/* The parts as one vector in the layout of cs_kit_projection_values (linear, end, angular; m and
 * rad; cs_kit_file_nvalues entries, owned by f). */
const double *cs_kit_file_values(const cs_kit_file *f);
/* Number of part values (Σ_kinds nparts × size). */
int64_t cs_kit_file_nvalues(const cs_kit_file *f);
/* Uses of every part of a kind (nparts entries, owned by f; 0 where the file gives no count). */
const int64_t *cs_kit_file_counts(const cs_kit_file *f, cs_kit_kind kind);
/* l_ρ of the kit's projection energy (m). */
double cs_kit_file_length_scale(const cs_kit_file *f);
/* Designs listed in the file (0 without `designs`). */
int64_t cs_kit_file_ndesigns(const cs_kit_file *f);
/* The structure family of the kit's designs: "cshell" (no `structure` key) or "orthogonal"
 * (orthogonal grids), NULL without designs (a design of either family may be projected onto it). */
const char *cs_kit_file_structure(const cs_kit_file *f);

#ifdef __cplusplus
}
#endif
#endif
