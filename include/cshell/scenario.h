/* cshell — rod scenarios: a set of independent rod problems (each a built rod with its
 * supports and loads), solved for their static equilibria, and the results (deformed state,
 * frames, energies, reactions, von Mises stress). The "cshell.scenario/1" file that defines
 * a scenario and the "cshell.result/1" file are in cshell/scenario_format.h, the picture in
 * cshell/scenario_picture.h.
 *
 * Design note: a scenario definition is plain data that borrows everything (the file reader
 * builds and owns it, and checks it completely before any solving). Solving leaves each rod at
 * its equilibrium and copies everything a result file or a picture needs into a result object
 * that no longer refers to the definition. */
#ifndef CSHELL_SCENARIO_H
#define CSHELL_SCENARIO_H

#include "cshell/base.h"
#include "cshell/newton.h"
#include "cshell/rod.h"
#include "cshell/section.h"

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

/* A point couple (N m) at a vertex (cs_rod_problem_add_couple). */
typedef struct cs_scenario_couple {
    int64_t vertex;
    double value[3];
} cs_scenario_couple;

/* One rod of a scenario (read-only view; everything borrowed from its owner). */
typedef struct cs_scenario_rod {
    const char *name;
    const char *material;        /* material name */
    const char *const *sections; /* section name per edge (ne entries) */
    int64_t nv;                  /* vertices */
    int64_t ne;                  /* edges: nv − 1, or nv for a closed rod */
    bool closed;                 /* a ring (cs_rod_def.closed) */
    const double *rest_points;   /* 3 nv rest polyline (m) */
    const double *initial;       /* initial state x (3 nv + ne): displacements and twists applied */
    int64_t nsupports;
    const cs_scenario_support *supports;
    int64_t nforces;
    const cs_scenario_force *forces;
    int64_t ncouples;
    const cs_scenario_couple *couples;
    const cs_rod *rod; /* the rod built from it (state = initial) */
    /* what solving needs */
    cs_rod_problem *problem;                /* the rod with its supports and loads (solving moves
                                               the rod's state) */
    double youngs, shear;                   /* the material's E and G (Pa), for the stress */
    double yield_stress;                    /* the material's yield stress (Pa), 0 when it has none */
    const cs_section *const *edge_sections; /* section of every edge (ne entries), for the stress */
} cs_scenario_rod;

/* A scenario to solve (all arrays borrowed). */
typedef struct cs_scenario_def {
    const char *name;            /* title (result files, pictures) */
    double gravity[3];           /* m/s² (pictures; the problems hold their own) */
    cs_newton_def newton;        /* Newton options of every rod */
    int64_t nrods;
    const cs_scenario_rod *rods;
} cs_scenario_def;

/* Empty definition: no name, no rods, no gravity, cs_newton_def_default(). */
cs_scenario_def cs_scenario_def_default(void);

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
    int64_t nv, ne;          /* vertices; edges: nv − 1, or nv for a closed rod (edge nv − 1 joins the
                                last vertex to the first) */
    const double *points;    /* 3 nv deformed positions (m) */
    const double *theta;     /* ne material angles (rad) */
    const double *frames;    /* 9 ne: per edge t, d1, d2 */
    const double *von_mises; /* nv von Mises stress per vertex (Pa) */
    double max_von_mises;    /* max over the rod (Pa) */
    int64_t nreactions;
    const cs_scenario_reaction *reactions;
} cs_scenario_rod_result;

/* Options of a scenario solve; each override beats the definition's Newton options. */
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

/* Solve every rod from its initial state (the rods' states change). A rod that does not
 * converge is not an error (see cs_scenario_result_status); NULL only on a fatal error (err
 * says which). */
cs_scenario_result *cs_scenario_solve(const cs_scenario_def *s, const cs_scenario_solve_def *def,
                                      cs_error *err);
/* Free a result and null the pointer. */
void cs_scenario_result_destroy(cs_scenario_result **r);
/* Name of the solved scenario (copied from its definition). */
const char *cs_scenario_result_name(const cs_scenario_result *r);
/* Number of rods. */
int64_t cs_scenario_result_count(const cs_scenario_result *r);
/* Rod i (0 <= i < count). */
const cs_scenario_rod_result *cs_scenario_result_rod(const cs_scenario_result *r, int64_t i);
/* Worst Newton status over the rods: CS_OK when all converged, else the first warning. */
cs_status cs_scenario_result_status(const cs_scenario_result *r);
/* True when every rod's equilibrium is stable (reduced Hessian positive definite). */
bool cs_scenario_result_stable(const cs_scenario_result *r);

#ifdef __cplusplus
}
#endif
#endif
