/* What `cshell optimize` reports about a deployed state (cli/optimize_report.c): deviations from
 * the target, stress, and the outputs built from them (report.json, report.md, history.csv,
 * pictures, the objective plot). */
#ifndef CS_CLI_OPTIMIZE_REPORT_H
#define CS_CLI_OPTIMIZE_REPORT_H

#include "cshell/cshell.h"

/* Measures of one deployed state (initial or final). */
typedef struct cs_opt_measure {
    cs_design_opt_eval ev;   /* objective and its terms */
    double max_deviation;    /* max over joints of the distance to the target / l0 */
    double rms_deviation;    /* root mean square of the same */
    double percentiles[5];   /* 5, 25, 50, 75, 95 % of the same */
    double max_von_mises;    /* Pa */
    double min_flat_angle;   /* rad */
    double alpha;            /* deployed average opening angle (rad) */
    double *vertex_deviation;/* per rod vertex (cs_linkage_von_mises_count), / l0 */
    double *vertex_stress;   /* per rod vertex (Pa) */
    const cs_section *section; /* borrowed: the beams' section (the first segment's material), for
                                  the pictures' tubes; NULL = lines */
} cs_opt_measure;

/* Measure lk's accepted state against target t (length scale l0); materials: the linkage's. */
cs_status cs_opt_measure_state(cs_linkage *lk, const cs_target *t, const cs_trimesh *mesh, double l0,
                                const cs_stress_material *materials, cs_opt_measure *m, cs_error *err);
/* Free the per-vertex arrays. */
void cs_opt_measure_free(cs_opt_measure *m);

/* Pictures of a measured state: coloured by deviation (path_dev) and by stress (path_stress), the
 * beams as shaded tubes of the section's width with a scale bar, as cshell deploy draws them. */
cs_status cs_opt_pictures(cs_linkage *lk, const cs_opt_measure *m, const char *which, const char *path_dev,
                          const char *path_stress, cs_error *err);

/* The run's summary for report.json / report.md. */
typedef struct cs_opt_summary {
    const char *design, *target, *method, *status, *message;
    int64_t iterations, evaluations, failed_evaluations, newton_iterations;
    double seconds, l0, E0;
    double w_target, w_fairness, w_curvature, attraction, min_angle; /* min_angle: ε (rad), NAN when off */
    double yield_stress;                                             /* Pa, NAN when not given */
    const cs_opt_measure *initial, *final;
    double max_stress_fraction, stress_exponent; /* the stress limit f (NAN when off) and its p-norm's p */
} cs_opt_summary;

/* report.json (cshell.optimize-report/1, docs/formats.md). */
cs_status cs_opt_write_report_json(const char *path, const cs_opt_summary *s, cs_error *err);
/* report.md and the same table as text (Table 3.2 of the thesis) into out (cs_free it). */
cs_status cs_opt_write_report_md(const char *path, const cs_opt_summary *s, char **text, cs_error *err);
/* history.csv: one row per accepted iterate. */
cs_status cs_opt_write_history(const char *path, const cs_design_optimize_row *rows, int64_t n, cs_error *err);
/* objective.png: J and its terms against the iteration (log scale). */
cs_status cs_opt_write_plot(const char *path, const cs_design_optimize_row *rows, int64_t n, cs_error *err);

#endif
