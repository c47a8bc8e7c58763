/* cshell — linkage files: the "cshell.linkage/1" JSON format (docs/formats.md) and OBJ line
 * graphs with an ElasticRods cross-section, loaded into a linkage definition with per-segment
 * stress materials, deployment defaults and an optional saved state; and writing a linkage
 * with its current state back to "cshell.linkage/1".
 *
 * Design note (reading). Like the rod scenario, a file is read strictly: unknown keys are
 * errors, and every problem is one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for
 * syntax, types, missing or unknown keys; CS_ERR_INVALID for values). The "materials" and
 * "sections" objects are read by the scenario's own readers (src/io/material_section.c), so
 * both formats share their syntax. The topology is checked here before cs_linkage_create, so
 * that its problems name the rod or joint: indices, a rod passing a joint twice, zero-length
 * segments, rest polylines that miss their end points, joints on fewer or more than two rods,
 * a rod graph that is not bipartite. Each rod is a joint sequence; it is cut into segments
 * between consecutive joints plus one segment from a free "start" point to its first joint and
 * one from its last joint to a free "end" point.
 *
 * Design note (state). A linkage's state is more than its reduced variables q: the joints keep
 * a source frame and every segment rod keeps reference frames transported along the path of
 * accepted states (cshell/linkage.h), and θ in q is measured from those. The saved "state"
 * therefore holds q (ω = 0, an accepted state), each joint's frame at q (bisector tangent and
 * normal) and the material director d1 of every edge of every segment. Reloading builds the
 * linkage at rest, walks it to the saved q in CS_LINKAGE_RESTORE_STEPS accepted steps (every
 * joint turned by the matching fraction of the rotation from its current to its saved frame,
 * so the frames and the reference twist are transported continuously), then sets each free θ
 * so that d1 matches the saved one, with every vertex twist on its branch in (−π, π]. The
 * result has the saved positions and material frames, hence the saved energy (checked against
 * the saved "energy" to a relative 1e-8; a mismatch is an error). */
#ifndef CSHELL_LINKAGE_FORMAT_H
#define CSHELL_LINKAGE_FORMAT_H

#include "cshell/base.h"
#include "cshell/deploy.h"
#include "cshell/linkage.h"
#include "cshell/linkage_cables.h"
#include "cshell/section.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_LINKAGE_FORMAT "cshell.linkage/1"
/* Accepted steps from the rest state to a saved state when a state is reloaded. */
#define CS_LINKAGE_RESTORE_STEPS 16

/* Deployment defaults of a file (its "deployment" object). */
typedef struct cs_linkage_deployment {
    double angle;        /* target average opening angle (rad), NAN when not given */
    double delta;        /* change of the average opening angle (rad), NAN when not given */
    int steps;           /* output states of the deployment; default 40 (as cs_deploy_def_default) */
    double perturbation; /* signed symmetry-breaking bump (m, cs_deploy_def); default 0 */
} cs_linkage_deployment;

/* How a file's joints are stacked ("stacking", docs/formats.md). */
typedef enum cs_linkage_stacking {
    CS_LINKAGE_STACK_SECTIONS = 0, /* rod A on top of rod B, their sections touching on the joint plane */
    CS_LINKAGE_STACK_NONE = 1,     /* both rods through the joint point */
    CS_LINKAGE_STACK_OFFSETS = 2   /* explicit offsets per joint */
} cs_linkage_stacking;

/* Mechanical model choices of a file that a caller may override (e.g. for OBJ imports). */
typedef struct cs_linkage_model_def {
    cs_linkage_rest rest;     /* flat or straight rest rods */
    bool rest_length_solve;   /* straight: solve the rest lengths of the assembled state (when the file
                                 gives none) before anything else */
    cs_linkage_stacking stacking; /* CS_LINKAGE_STACK_SECTIONS or CS_LINKAGE_STACK_NONE */
} cs_linkage_model_def;

/* A loaded linkage file. */
typedef struct cs_linkage_file cs_linkage_file;

/* Read, parse and validate a cshell.linkage/1 file (CS_ERR_IO when it cannot be read). */
cs_linkage_file *cs_linkage_file_load(const char *path, cs_error *err);
/* Same from text; source names it in messages. */
cs_linkage_file *cs_linkage_file_parse(const char *text, const char *source, cs_error *err);
/* Import an OBJ line graph (cshell/linkage_obj.h) with one ElasticRods cross-section JSON file
 * for every rod ("young" read in MPa, the ElasticRods convention; coordinates in metres).
 * Defaults: 10 edges per segment, every joint actuated, pin at the joint nearest the centroid. */
cs_linkage_file *cs_linkage_file_from_obj(const char *obj_path, const char *section_json_path, cs_error *err);
/* Same from texts in memory (obj_source and section_source name them in messages). */
cs_linkage_file *cs_linkage_file_from_obj_text(const char *obj_text, const char *obj_source,
                                               const char *section_text, const char *section_source, cs_error *err);
/* Free and null. */
void cs_linkage_file_destroy(cs_linkage_file **f);

/* The definition (average-angle mode, actuation and pin resolved), valid while f lives. */
const cs_linkage_def *cs_linkage_file_def(const cs_linkage_file *f);
/* Stress material of every segment (cs_linkage_file_def(f)->nsegments entries). */
const cs_stress_material *cs_linkage_file_stress(const cs_linkage_file *f);
/* Yield stress of every segment's material (Pa, nsegments entries; NAN where the material gives
 * no "yield_stress"). */
const double *cs_linkage_file_yield_stress(const cs_linkage_file *f);
/* The file's "name", or NULL when it has none. */
const char *cs_linkage_file_name(const cs_linkage_file *f);
/* The default material's yield stress (Pa, its "yield_stress"), NAN when the file gives none. */
double cs_linkage_file_default_yield_stress(const cs_linkage_file *f);
/* The default section (for swept-solid export). */
const cs_section *cs_linkage_file_section(const cs_linkage_file *f);
/* Deployment defaults. */
cs_linkage_deployment cs_linkage_file_deployment(const cs_linkage_file *f);
/* The bump that buckles the file's linkage to a side (direction +1 up, −1 down; 0: the file's own,
 * possibly 0): the file's perturbation with that sign, or CS_SIDE_BUMP of its joints' xy diagonal (m). */
double cs_linkage_file_perturbation(const cs_linkage_file *f, int direction);
/* The bump that picks a buckling side where none is stored: this fraction of the layout's xy diagonal. */
#define CS_SIDE_BUMP 1e-3
/* The file's cables (*n entries, owned by f; docs/formats.md "Cables"), set on every linkage that
 * cs_linkage_file_create builds (before a saved state is restored: default rest lengths are the flat
 * spans). A written file holds the cables' current rest lengths (1 − s) L̂. */
const cs_linkage_cable_def *cs_linkage_file_cables(const cs_linkage_file *f, int64_t *n);
/* The file's deployment by cables: the target shortening of its cables ("deployment": {"shortening"},
 * in (0, 1)), 0 when it gives none. */
double cs_linkage_file_shortening(const cs_linkage_file *f);
/* True when the file has a saved state. */
bool cs_linkage_file_has_state(const cs_linkage_file *f);

/* The file's model choices. */
cs_linkage_model_def cs_linkage_file_model(const cs_linkage_file *f);
/* Override them (rest state, rest-length solve, stacking: sections or none); a file's own rest
 * lengths are dropped when the rest state changes. Validated by building the linkage once. */
cs_status cs_linkage_file_set_model(cs_linkage_file *f, const cs_linkage_model_def *m, cs_error *err);

/* Build the linkage (average-angle mode) and, when the file has a state, restore it (design
 * note); the linkage's accepted state is then the start state. A straight-rest file without rest
 * lengths and with the rest-length solve on (the default for OBJ imports) is first relaxed by
 * cs_linkage_rest_length_solve (defaults), whose report goes to rep when not NULL (zeroed when no
 * solve ran); its failure is an error. */
cs_linkage *cs_linkage_file_create_report(const cs_linkage_file *f, cs_rest_length_report *rep, cs_error *err);
/* The same without the report. */
cs_linkage *cs_linkage_file_create(const cs_linkage_file *f, cs_error *err);

/* The file (its definition, deployment settings dep, or the file's when NULL) with the accepted
 * state of lk (created from f) as cshell.linkage/1 text (cs_free() it). */
char *cs_linkage_file_json(const cs_linkage_file *f, cs_linkage *lk, const cs_linkage_deployment *dep,
                           cs_error *err);
/* Write that text to path atomically. */
cs_status cs_linkage_file_write(const cs_linkage_file *f, cs_linkage *lk, const cs_linkage_deployment *dep,
                                const char *path, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
