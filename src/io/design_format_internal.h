/* What the writer of a loaded design file (design_write.c, cs_design_file_format_q) reads of it
 * beyond the public accessors: the parsed JSON and the source name (design_format.c). */
#ifndef CS_IO_DESIGN_FORMAT_INTERNAL_H
#define CS_IO_DESIGN_FORMAT_INTERNAL_H

#include <jansson.h>

#include "cshell/design_format.h"

/* The file's JSON as read (owned by f). */
const json_t *csi_design_file_json(const cs_design_file *f);
/* The name that starts the file's messages ("<design>" when it has none). */
const char *csi_design_file_source(const cs_design_file *f);

#endif
