/* Pieces of kit.json (cshell.kit/1, docs/formats.md) shared by the kits of C-shell designs
 * (cmd_kit.c) and of orthogonal grids (kit_ortho.c). */
#ifndef CS_CLI_KIT_JSON_H
#define CS_CLI_KIT_JSON_H

#include "cshell/cshell.h"

/* `      "file": "PATH",` with quotes and backslashes escaped. */
void cs_cli_kit_json_file(cs_atomic_file *f, cs_error *err, const char *path);
/* The head of kit.json: format, length scale, projection energy P and every kind's parts with
 * their use counts among the nel elements el (nparts per kind). */
void cs_cli_kit_json_parts(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, double P,
                           const cs_kit_element *el, int64_t nel, const int *nparts);
/* A design's "elements" array: its n elements el with their parts (assign) and mirroring, each
 * from index el0 of the projection's. */
void cs_cli_kit_json_elements(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_element *el,
                              int64_t el0, int64_t n);

#endif
