/* cshell — cables in files: the "cables" list of cshell.linkage/1 and the standalone
 * "cshell.cables/1" file that `cshell deploy --cables` reads (docs/formats.md "Cables").
 *
 * Design note. Each cable is {"from": END, "to": END, "stiffness": EA, "rest_length": L̂}, END a
 * joint index, {"segment": s, "vertex": v} (a free vertex of a segment's rod, in rod order) or
 * {"anchor": [x, y, z]} (a fixed point), rest_length optional (default: the span in the state the
 * cables are set in, the flat state of a linkage file without a saved state). Read strictly, like
 * the other readers: one line "<file>: <json.path>: <problem>"; indices are checked against the
 * linkage when the cables are set on it (cs_cables_file_apply, cs_linkage_file_create), whose
 * message names the file, the list and the field. */
#ifndef CSHELL_CABLES_FORMAT_H
#define CSHELL_CABLES_FORMAT_H

#include "cshell/base.h"
#include "cshell/linkage_cables.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_CABLES_FORMAT "cshell.cables/1"

/* A loaded cables file. */
typedef struct cs_cables_file cs_cables_file;

/* Read, parse and validate a cshell.cables/1 file (CS_ERR_IO when it cannot be read). */
cs_cables_file *cs_cables_file_load(const char *path, cs_error *err);
/* Same from text; source names it in messages. */
cs_cables_file *cs_cables_file_parse(const char *text, const char *source, cs_error *err);
/* Free and null. */
void cs_cables_file_destroy(cs_cables_file **f);
/* The cables (*n entries, owned by f). */
const cs_linkage_cable_def *cs_cables_file_cables(const cs_cables_file *f, int64_t *n);
/* Set them on lk (replacing its cables): CS_ERR_INVALID "<file>: cables: cable k: ..." when an
 * index does not fit the linkage (cs_linkage_set_cables). */
cs_status cs_cables_file_apply(const cs_cables_file *f, cs_linkage *lk, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
