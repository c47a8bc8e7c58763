/* The "cables" list shared by cshell.linkage/1 and cshell.cables/1 (cshell/cables_format.h):
 * reading it from a document and writing a linkage's cables back. */
#ifndef CS_IO_CABLES_FORMAT_H
#define CS_IO_CABLES_FORMAT_H

#include "cshell/linkage_cables.h"
#include "io/json_read.h"

/* The optional list root["cables"] into a new array *out (*n entries, NULL and 0 when absent or
 * empty); the cables' via points follow them in the same allocation: one cs_free(*out) frees all. */
cs_status csi_cables_read(csi_json_reader *r, const json_t *root, cs_linkage_cable_def **out, int64_t *n);
/* The cables of lk with their current rest lengths (1 − s) L̂ as a JSON list (NULL without cables). */
json_t *csi_cables_json(const cs_linkage *lk);
/* Set n cables on lk; a refusal is CS_ERR_INVALID "<source>: cables: <reason>". */
cs_status csi_cables_apply(const char *source, int64_t n, const cs_linkage_cable_def *c, cs_linkage *lk,
                           cs_error *err);

#endif
