/* What `cshell analyze` measures on a loaded equilibrium and writes (report.json, report.md), and
 * the utilization warnings that `cshell deploy` shares. */
#ifndef CS_CLI_ANALYZE_REPORT_H
#define CS_CLI_ANALYZE_REPORT_H

#include "commands.h"

/* The loaded equilibrium's figures (arrays owned, cs_analysis_result_free). */
typedef struct cs_analysis_result {
    cs_newton_report newton;
    double energy, load_energy;           /* J: total, of which the loads' potential */
    double *vertex_displacement;          /* per rod vertex (m, cs_linkage_von_mises order) */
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
    int nmodes;
    double *mode_hz;
    bool has_ramp;
    cs_load_ramp_report ramp;
} cs_analysis_result;

/* Free the arrays and zero the struct. */
void cs_analysis_result_free(cs_analysis_result *r);
/* The figures of lk's accepted (loaded) state: displacements from the deployed q0 and rod states
 * ghost, reactions from the gradient g on the fixed variables (and the sliding penalties), stress
 * and utilization with the file's materials. */
cs_status cs_analysis_collect(cs_linkage *lk, const cs_linkage_file *file, const bool *fixed,
                              const cs_linkage_support *supports, int64_t nsupports, const double *q0,
                              const double *ghost, const double *g, cs_analysis_result *res, cs_error *err);
/* Amplitude that moves the largest position entry of v by a tenth of the joints' extent. */
double cs_analysis_mode_amplitude(const cs_linkage *lk, const double *v);
/* |x − base| at every rod vertex of lk's accepted state (base: rod states segment by segment). */
void cs_analysis_vertex_motion(const cs_linkage *lk, const double *base, double *motion);
/* Print the utilization warnings of res (one line per rod above 1; a note when no material has a
 * yield stress). */
void cs_analysis_warnings(const char *cmd, const char *input, const cs_analysis_result *res);
/* Utilization warnings of a state with vertex stresses vm and the file's yield stresses (deploy). */
void cs_cli_utilization_warnings(const char *cmd, const char *input, const cs_linkage *lk,
                                 const cs_linkage_file *file, const double *vm);
/* report.json (cshell.analysis-report/1) and report.md. */
cs_status cs_analysis_report_write(const char *json_path, const char *md_path, const char *input, const char *loads,
                                   const cs_linkage *lk, const cs_linkage_support *supports, int64_t nsupports,
                                   const cs_analysis_result *res, cs_error *err);

#endif
