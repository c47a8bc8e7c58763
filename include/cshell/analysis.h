/* cshell — structural analysis of a deployed linkage: its equilibrium under loads and supports
 * (cshell/linkage_loads.h) and what is measured on it: displacements, support reactions, von
 * Mises stress and utilization (docs/analysis.md; the figures of `cshell analyze`'s report,
 * docs/formats.md "Analysis report").
 *
 * Design note. The deployed (accepted) state is the reference: the supports' fixed mask and the
 * hold of the deployment (cs_linkage_support_mask; with CS_HOLD_TORQUE the deployed state's
 * actuation torque τ = ∂E/∂ᾱ holds ᾱ) are set, the loads at factor 1 with the supports' sliding
 * planes (cs_linkage_loads.sliding, replacing the loads' own: the charts of the tilted ones,
 * cshell/linkage_loads.h), and Newton solves from the deployed state with the energy test off, so
 * that it converges on the forces: the reactions are read from the model's gradient of the energy
 * with the loads on the fixed variables (at equilibrium a support supplies what the shell does not
 * balance; a sliding support's on its slot, along its normal, exact for any plane); they balance
 * the applied load (cs_linkage_load_resultant). The linkage is left at the loaded equilibrium with
 * the loads set, for modes (cshell/linkage_modes.h with the result's mask) or a load ramp
 * (cs_linkage_load_ramp from the result's deployed snapshot). */
#ifndef CSHELL_ANALYSIS_H
#define CSHELL_ANALYSIS_H

#include "cshell/base.h"
#include "cshell/linkage.h"
#include "cshell/linkage_loads.h"
#include "cshell/newton.h"
#include "cshell/stress.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What to analyse. */
typedef struct cs_analysis_def {
    const cs_linkage_loads *loads;       /* required (borrowed; its hold_torque is set by the hold) */
    int64_t nsupports;
    const cs_linkage_support *supports;  /* borrowed; 0 / NULL = every joint the linkage pins, fixed */
    cs_deployment_hold hold;             /* default CS_HOLD_LOCKED */
    const cs_stress_material *materials; /* nsegments (borrowed); required */
    const double *yield_stress;          /* nsegments (Pa, <= 0 = none) for the utilization; default NULL (none) */
    cs_newton_def newton;                /* default cs_newton_def_default() with 200 iterations and energy_tol 0 */
} cs_analysis_def;

/* Defaults (documented per field above). */
cs_analysis_def cs_analysis_def_default(void);

/* The loaded equilibrium's figures (arrays owned; cs_analysis_result_free). Per-vertex arrays are
 * in cs_linkage_von_mises order. */
typedef struct cs_analysis_result {
    cs_newton_report newton;
    bool solved;                          /* the setup succeeded and the solve ran */
    bool default_supports;                /* no supports given: the linkage's pinned joints were clamped */
    cs_linkage_support *supports;         /* nsupports: the supports used */
    int64_t nsupports;
    bool *fixed;                          /* nvars: the fixed mask of the supports and hold */
    double *q0;                           /* nvars: the deployed state */
    double *ghost;                        /* the deployed rod states, segment by segment (cs_rod_nvars each) */
    cs_linkage_snapshot *deployed;        /* the deployed state (e.g. the start of a load ramp) */
    double energy, load_energy;           /* J: total, of which the loads' potential */
    double *vertex_displacement;          /* per rod vertex (m) */
    double *joint_displacement;           /* per joint (m) */
    double max_displacement;              /* over rod vertices */
    int64_t max_displacement_segment, max_displacement_vertex;
    double max_joint_displacement;
    int64_t max_joint;
    double *reactions;                    /* 6 per support: force (N), moment (N m; fixed supports) */
    double reaction_sum[3], load_total[3]; /* N: Σ reactions and the applied load at factor 1 */
    double *vertex_stress;                /* von Mises (Pa) */
    double max_stress, deployed_max_stress;
    int64_t max_stress_segment, max_stress_vertex, max_stress_rod;
    double *vertex_utilization, *rod_utilization; /* σ/σ_yield (0 / NAN where no yield stress) */
    int64_t nrods;
    double max_utilization;               /* NAN: no yield stress anywhere */
    int64_t max_utilization_rod;
    double min_yield;                     /* smallest yield stress of the segments (Pa), 0 when none */
    bool every_yield;                     /* every segment has a yield stress */
    double hold_torque;                   /* N m (torque hold), NAN when locked */
    int nmodes;                           /* filled by the caller (`cshell analyze --modes`) */
    double *mode_hz;                      /* nmodes (owned) */
    bool has_ramp;                        /* filled by the caller (`cshell analyze --ramp`) */
    cs_load_ramp_report ramp;
} cs_analysis_result;

/* The equilibrium of lk under def's loads and supports from its accepted (deployed) state, and
 * its figures (design note; res overwritten). Setup errors (an index out of range, no support,
 * a bad hold) leave res->solved false; after the solve Newton's status is returned (a warning such
 * as CS_NOT_CONVERGED still fills res), a fatal one with res->solved true. */
cs_status cs_linkage_analyze(cs_linkage *lk, const cs_analysis_def *def, cs_analysis_result *res, cs_error *err);
/* Free the arrays and snapshot and zero the struct. */
void cs_analysis_result_free(cs_analysis_result *res);
/* |x − base| at every rod vertex of lk's accepted state (cs_linkage_von_mises order; base: rod
 * states segment by segment, as cs_analysis_result.ghost), into motion. */
void cs_linkage_vertex_motion(const cs_linkage *lk, const double *base, double *motion);

#ifdef __cplusplus
}
#endif
#endif
