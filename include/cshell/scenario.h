/* cshell — rod scenarios: load and validate a "cshell.scenario/1" file, solve every
 * rod for its equilibrium, and write the "cshell.result/1" file (docs/formats.md).
 *
 * Design note: a scenario is a set of independent rods, each with its own supports
 * and loads. Loading validates everything that can be checked before solving
 * (structure, types, ranges, names, indices, section meshes, rod construction,
 * initial state), so an input error is always reported before any time is spent,
 * as one line "<file>: <json.path>: <problem>" (CS_ERR_PARSE for the file's
 * structure: syntax, types, missing or unknown keys; CS_ERR_INVALID for values).
 * Solving leaves each rod at its equilibrium and copies everything the result file
 * needs into a result object that no longer refers to the scenario. */
#ifndef CSHELL_SCENARIO_H
#define CSHELL_SCENARIO_H

#include "cshell/base.h"
#include "cshell/newton.h"
#include "cshell/render.h"
#include "cshell/rod.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Kind of support of a rod. */
typedef enum cs_scenario_support_kind {
    CS_SUPPORT_CLAMP = 0,        /* the end's two vertices and its edge angle fixed */
    CS_SUPPORT_PIN = 1,          /* chosen position components of one vertex fixed */
    CS_SUPPORT_DISPLACEMENT = 2, /* one vertex fixed at its initial position + value */
    CS_SUPPORT_TWIST = 3         /* an end clamped and its edge turned by angle */
} cs_scenario_support_kind;

/* One support as read from the file. */
typedef struct cs_scenario_support {
    cs_scenario_support_kind kind;
    int end;         /* clamp, twist: 0 = start, 1 = end */
    int64_t vertex;  /* pin, displacement */
    bool mask[3];    /* pin: fixed components x, y, z (displacement: all true) */
    double value[3]; /* displacement (m) */
    double angle;    /* twist (rad) */
} cs_scenario_support;

/* A point force (N) at a vertex. */
typedef struct cs_scenario_force {
    int64_t vertex;
    double value[3];
} cs_scenario_force;

/* One rod of a loaded scenario (read-only view, owned by the scenario). */
typedef struct cs_scenario_rod {
    const char *name;
    const char *material;        /* material name */
    const char *const *sections; /* section name per edge (ne entries) */
    int64_t nv;                  /* vertices */
    const double *rest_points;   /* 3 nv rest polyline (m) */
    const double *initial;       /* initial state x (3 nv + ne): displacements and twists applied */
    int64_t nsupports;
    const cs_scenario_support *supports;
    int64_t nforces;
    const cs_scenario_force *forces;
    const cs_rod *rod; /* the rod built from it (state = initial) */
} cs_scenario_rod;

typedef struct cs_scenario cs_scenario;

/* Read, parse and validate a scenario file (CS_ERR_IO when it cannot be read). */
cs_scenario *cs_scenario_load(const char *path, cs_error *err);
/* Parse and validate scenario text; source names it in error messages. */
cs_scenario *cs_scenario_parse(const char *text, const char *source, cs_error *err);
/* Free a scenario and null the pointer. */
void cs_scenario_destroy(cs_scenario **s);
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

/* A reaction at a support: a force on a fixed vertex or a torque on a fixed edge angle. */
typedef struct cs_scenario_reaction {
    bool is_torque; /* false: force on vertex index; true: torque about the tangent of edge index */
    int64_t index;  /* vertex or edge */
    double value[3]; /* force (N); torque (N m) in value[0] */
} cs_scenario_reaction;

/* Equilibrium of one rod (read-only view, owned by the result). */
typedef struct cs_scenario_rod_result {
    const char *name;
    cs_newton_report report;    /* status, iterations, stability, gradient norm */
    cs_rod_energy_terms energy; /* elastic energy terms (J) */
    double external_energy;     /* potential of the loads (J) */
    double total_energy;        /* elastic + external (J) */
    int64_t nv, ne;
    const double *points;    /* 3 nv deformed positions (m) */
    const double *theta;     /* ne material angles (rad) */
    const double *frames;    /* 9 ne: per edge t, d1, d2 */
    const double *von_mises; /* nv von Mises stress per vertex (Pa) */
    double max_von_mises;    /* max over the rod (Pa) */
    int64_t nreactions;
    const cs_scenario_reaction *reactions;
} cs_scenario_rod_result;

/* Options of a scenario solve; each override beats the file's solver settings. */
typedef struct cs_scenario_solve_def {
    int max_iterations; /* > 0: iteration limit per rod; default 0 (the file's) */
    double tolerance;   /* > 0: relative gradient tolerance; default 0 (the file's) */
    bool verbose;       /* true: print Newton iterations to stderr; default false (the file's) */
    /* Called after each rod is solved (e.g. for a progress line); may be NULL. */
    void (*progress)(void *ctx, const cs_scenario_rod_result *rod);
    void *progress_ctx; /* passed to progress; default NULL */
} cs_scenario_solve_def;

/* Default solve options (no overrides, no progress callback). */
cs_scenario_solve_def cs_scenario_solve_def_default(void);

typedef struct cs_scenario_result cs_scenario_result;

/* Solve every rod from its initial state. A rod that does not converge is not an error
 * (see cs_scenario_result_status); NULL only on a fatal error (err says which). */
cs_scenario_result *cs_scenario_solve(cs_scenario *s, const cs_scenario_solve_def *def,
                                      cs_error *err);
/* Free a result and null the pointer. */
void cs_scenario_result_destroy(cs_scenario_result **r);
/* Number of rods. */
int64_t cs_scenario_result_count(const cs_scenario_result *r);
/* Rod i (0 <= i < count). */
const cs_scenario_rod_result *cs_scenario_result_rod(const cs_scenario_result *r, int64_t i);
/* Worst Newton status over the rods: CS_OK when all converged, else the first warning. */
cs_status cs_scenario_result_status(const cs_scenario_result *r);
/* True when every rod's equilibrium is stable (reduced Hessian positive definite). */
bool cs_scenario_result_stable(const cs_scenario_result *r);
/* The result as "cshell.result/1" JSON text (free() it). */
char *cs_scenario_result_json(const cs_scenario_result *r, cs_error *err);
/* Write the result file atomically. */
cs_status cs_scenario_result_write(const cs_scenario_result *r, const char *path, cs_error *err);
/* Picture of the solved scenario: rest shapes in grey, deformed shapes coloured by von Mises
 * stress, supports and loads marked (def NULL = cs_render_def_default()). */
cs_status cs_scenario_picture_png(const cs_scenario *s, const cs_scenario_result *r,
                                  const char *path, const cs_render_def *def, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
