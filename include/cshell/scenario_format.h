/* cshell — the "cshell.scenario/1" file (load and validate into a scenario definition) and the
 * "cshell.result/1" file of its solution (docs/formats.md).
 *
 * Design note: loading validates everything that can be checked before solving (structure,
 * types, ranges, names, indices, section meshes, rod construction, initial state, supports
 * and loads registered with each rod's problem), so an input error is always reported before
 * any time is spent, as one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for the file's
 * structure: syntax, types, missing or unknown keys; CS_ERR_INVALID for values). The loaded
 * scenario owns its rods, problems, materials and sections and lends them to its definition
 * (cs_scenario_definition), which cs_scenario_solve (cshell/scenario.h) takes. */
#ifndef CSHELL_SCENARIO_FORMAT_H
#define CSHELL_SCENARIO_FORMAT_H

#include "cshell/base.h"
#include "cshell/newton.h"
#include "cshell/scenario.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct cs_scenario cs_scenario;

/* Read, parse and validate a scenario file (CS_ERR_IO when it cannot be read). */
cs_scenario *cs_scenario_load(const char *path, cs_error *err);
/* Parse and validate scenario text; source names it in error messages. */
cs_scenario *cs_scenario_parse(const char *text, const char *source, cs_error *err);
/* Free a scenario and null the pointer. */
void cs_scenario_destroy(cs_scenario **s);
/* The definition to solve (valid while s lives; solving moves the state of its rods). */
const cs_scenario_def *cs_scenario_definition(const cs_scenario *s);
/* Scenario name (the "name" field, else the source's file name without directory and .json). */
const char *cs_scenario_name(const cs_scenario *s);
/* Number of rods. */
int64_t cs_scenario_rod_count(const cs_scenario *s);
/* Rod i (0 <= i < count). */
const cs_scenario_rod *cs_scenario_rod_at(const cs_scenario *s, int64_t i);
/* Gravity acceleration (m/s², 3 entries; zero when the file has none). */
const double *cs_scenario_gravity(const cs_scenario *s);
/* Newton options from the file's "solver" object (defaults where absent). */
cs_newton_def cs_scenario_newton_def(const cs_scenario *s);

/* The result as "cshell.result/1" JSON text (cs_free() it). */
char *cs_scenario_result_json(const cs_scenario_result *r, cs_error *err);
/* Write the result file atomically. */
cs_status cs_scenario_result_write(const cs_scenario_result *r, const char *path, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
