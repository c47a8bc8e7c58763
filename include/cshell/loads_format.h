/* cshell — load files: the "cshell.loads/1" JSON format (docs/formats.md "Loads"): self-weight,
 * point forces and couples at joints, point forces at rod vertices, distributed loads on rods,
 * supports at joints and how the deployment is held, for `cshell analyze`.
 *
 * Design note. Like the other readers, a file is read strictly: unknown keys are errors and
 * every problem is one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for syntax, types,
 * missing or unknown keys; CS_ERR_INVALID for values). Indices refer to a linkage the file does
 * not name, so they are checked against it by cs_loads_file_check, whose messages still name the
 * file and the field. */
#ifndef CSHELL_LOADS_FORMAT_H
#define CSHELL_LOADS_FORMAT_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/linkage_loads.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_LOADS_FORMAT "cshell.loads/1"

/* A loaded load file. */
typedef struct cs_loads_file cs_loads_file;

/* Read, parse and validate a cshell.loads/1 file (CS_ERR_IO when it cannot be read). */
cs_loads_file *cs_loads_file_load(const char *path, cs_error *err);
/* Same from text; source names it in messages. */
cs_loads_file *cs_loads_file_parse(const char *text, const char *source, cs_error *err);
/* Free and null. */
void cs_loads_file_destroy(cs_loads_file **f);

/* The loads (gravity = g times the unit direction; sliding supports included; hold_torque 0),
 * arrays owned by f. */
const cs_linkage_loads *cs_loads_file_loads(const cs_loads_file *f);
/* The supports (*n entries, owned by f; sliding ones included). */
const cs_linkage_support *cs_loads_file_supports(const cs_loads_file *f, int64_t *n);
/* How the deployment is held ("deployment": "locked", the default, or "torque"). */
cs_deployment_hold cs_loads_file_hold(const cs_loads_file *f);
/* Check every index against lk (joints, segments, rod vertices, rods; a torque hold needs
 * average-angle variables): CS_ERR_INVALID "<file>: <field>: ..." for the first one out of range. */
cs_status cs_loads_file_check(const cs_loads_file *f, const cs_linkage *lk, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
