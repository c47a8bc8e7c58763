/* What `cshell analyze` measures and writes (see analyze_report.h; formats in docs/formats.md
 * "Analysis report"). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "analyze_report.h"

double cs_analysis_mode_amplitude(const cs_linkage *lk, const double *v)
{
    const double *q = cs_linkage_state(lk);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, vmax = 0, d2 = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) {
            int64_t i = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c;
            lo[c] = fmin(lo[c], q[i]), hi[c] = fmax(hi[c], q[i]);
            vmax = fmax(vmax, fabs(v[i]));
        }
    for (int c = 0; c < 3; ++c) d2 += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return vmax > 0 ? 0.1 * sqrt(d2) / vmax : 0.0;
}

static void utilization_lines(const char *cmd, const char *input, int64_t nrods, const double *rod_util, double max)
{
    if (!isfinite(max)) {
        fprintf(stderr, "%s: %s: no material gives a yield stress: utilization not evaluated\n", cmd, input);
        return;
    }
    for (int64_t r = 0; r < nrods; ++r)
        if (rod_util[r] > 1)
            cs_cli_error("warning: %s: rod %lld: von Mises stress %.4g times the yield stress", input, (long long)r,
                         rod_util[r]);
}

void cs_analysis_warnings(const char *cmd, const char *input, const cs_analysis_result *res)
{
    if (res->rod_utilization) utilization_lines(cmd, input, res->nrods, res->rod_utilization, res->max_utilization);
}

void cs_cli_utilization_warnings(const char *cmd, const char *input, const cs_linkage *lk,
                                 const cs_linkage_file *file, const double *vm)
{
    int64_t nr = cs_linkage_nrods(lk);
    double *u = cs_malloc(sizeof(double) * (size_t)(nr > 0 ? nr : 1));
    if (!u) return;
    double max = cs_linkage_utilization(lk, vm, cs_linkage_file_yield_stress(file), u, NULL);
    if (isfinite(max)) utilization_lines(cmd, input, nr, u, max);
    cs_free(u);
}

/* ---------------------------------------------------------------------------------- */
/* report.json */

static void json_vec(cs_atomic_file *f, cs_error *err, const char *key, const double *v, bool comma)
{
    cs_atomic_printf(f, err, "    \"%s\": [%.17g, %.17g, %.17g]%s\n", key, v[0], v[1], v[2], comma ? "," : "");
}

static const char *const support_names[] = {"fixed", "pinned", "sliding"};

static cs_status write_json(const char *path, const char *input, const char *loads, const cs_linkage *lk,
                            const cs_linkage_support *sup, int64_t nsup, const cs_analysis_result *r, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.analysis-report/1\",\n");
    cs_cli_json_string(f, err, "linkage", input);
    cs_cli_json_string(f, err, "loads", loads);
    cs_atomic_printf(f, err, "  \"equilibrium\": {\n    \"status\": \"%s\",\n    \"stable\": %s,\n    \"iterations\": %d,\n",
                     cs_status_name(r->newton.status), r->newton.stable ? "true" : "false", r->newton.iterations);
    cs_cli_json_number(f, err, "gradient_norm", r->newton.grad_norm, true);
    cs_cli_json_number(f, err, "energy", r->energy, true);
    cs_cli_json_number(f, err, "load_energy", r->load_energy, true);
    cs_cli_json_number(f, err, "hold_torque", r->hold_torque, false);
    cs_atomic_printf(f, err, "  },\n  \"displacement\": {\n");
    cs_cli_json_number(f, err, "max", r->max_displacement, true);
    cs_atomic_printf(f, err, "    \"max_segment\": %lld,\n    \"max_vertex\": %lld,\n",
                     (long long)r->max_displacement_segment, (long long)r->max_displacement_vertex);
    cs_cli_json_number(f, err, "max_joint", r->max_joint_displacement, true);
    cs_atomic_printf(f, err, "    \"max_joint_index\": %lld,\n    \"joints\": [", (long long)r->max_joint);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        cs_atomic_printf(f, err, "%s%.17g", j ? ", " : "", r->joint_displacement[j]);
    cs_atomic_printf(f, err, "]\n  },\n  \"supports\": [\n");
    for (int64_t k = 0; k < nsup; ++k) {
        const double *re = r->reactions + 6 * k;
        cs_atomic_printf(f, err, "    {\"joint\": %lld, \"type\": \"%s\", \"force\": [%.17g, %.17g, %.17g], "
                         "\"moment\": [%.17g, %.17g, %.17g]}%s\n", (long long)sup[k].joint, support_names[sup[k].kind],
                         re[0], re[1], re[2], re[3], re[4], re[5], k + 1 < nsup ? "," : "");
    }
    cs_atomic_printf(f, err, "  ],\n  \"balance\": {\n");
    json_vec(f, err, "reaction_sum", r->reaction_sum, true);
    json_vec(f, err, "applied_load", r->load_total, false);
    cs_atomic_printf(f, err, "  },\n  \"stress\": {\n");
    cs_cli_json_number(f, err, "max_von_mises", r->max_stress, true);
    cs_cli_json_number(f, err, "deployed_max_von_mises", r->deployed_max_stress, true);
    cs_atomic_printf(f, err, "    \"max_segment\": %lld,\n    \"max_vertex\": %lld,\n    \"max_rod\": %lld\n  },\n",
                     (long long)r->max_stress_segment, (long long)r->max_stress_vertex, (long long)r->max_stress_rod);
    cs_atomic_printf(f, err, "  \"utilization\": {\n");
    cs_cli_json_number(f, err, "max", r->max_utilization, true);
    cs_atomic_printf(f, err, "    \"max_rod\": %lld,\n    \"rods\": [", (long long)r->max_utilization_rod);
    for (int64_t k = 0; k < cs_linkage_nrods(lk); ++k) {
        if (isfinite(r->rod_utilization[k])) cs_atomic_printf(f, err, "%s%.17g", k ? ", " : "", r->rod_utilization[k]);
        else cs_atomic_printf(f, err, "%snull", k ? ", " : "");
    }
    cs_atomic_printf(f, err, "]\n  },\n  \"modes_hz\": [");
    for (int k = 0; k < r->nmodes; ++k) cs_atomic_printf(f, err, "%s%.17g", k ? ", " : "", r->mode_hz[k]);
    cs_atomic_printf(f, err, "],\n  \"ramp\": ");
    if (!r->has_ramp) cs_atomic_printf(f, err, "null\n}\n");
    else {
        static const char *const ends[] = {"critical", "stress", "lambda_max", "steps"};
        cs_atomic_printf(f, err, "{\n    \"end\": \"%s\",\n", ends[r->ramp.end]);
        cs_cli_json_number(f, err, "critical_load_factor", r->ramp.lambda_critical, true);
        cs_cli_json_number(f, err, "stable_load_factor", r->ramp.lambda_stable, true);
        cs_cli_json_number(f, err, "lowest_eigenvalue", r->ramp.lowest_eigenvalue, true);
        cs_cli_json_number(f, err, "max_von_mises", r->ramp.max_stress, true);
        cs_atomic_printf(f, err, "    \"steps\": %d\n  }\n}\n", r->ramp.steps);
    }
    return cs_atomic_commit(&f, err);
}

/* ---------------------------------------------------------------------------------- */
/* report.md */

static cs_status write_md(const char *path, const char *input, const char *loads, const cs_linkage *lk,
                          const cs_linkage_support *sup, int64_t nsup, const cs_analysis_result *r, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "# Structural analysis\n\n`%s` under `%s`.\n\n", input, loads);
    cs_atomic_printf(f, err, "| quantity | value |\n|---|---|\n");
    cs_atomic_printf(f, err, "| equilibrium | %s, %s, %d Newton iterations |\n", cs_status_name(r->newton.status),
                     r->newton.stable ? "stable" : "NOT stable", r->newton.iterations);
    if (isfinite(r->hold_torque)) cs_atomic_printf(f, err, "| hold torque (deployment) | %.6g N m |\n", r->hold_torque);
    cs_atomic_printf(f, err, "| max displacement | %.6g mm (segment %lld, vertex %lld) |\n", r->max_displacement * 1e3,
                     (long long)r->max_displacement_segment, (long long)r->max_displacement_vertex);
    cs_atomic_printf(f, err, "| max joint displacement | %.6g mm (joint %lld) |\n", r->max_joint_displacement * 1e3,
                     (long long)r->max_joint);
    cs_atomic_printf(f, err, "| max von Mises stress | %.6g MPa (rod %lld, segment %lld, vertex %lld); deployed %.6g MPa |\n",
                     r->max_stress * 1e-6, (long long)r->max_stress_rod, (long long)r->max_stress_segment,
                     (long long)r->max_stress_vertex, r->deployed_max_stress * 1e-6);
    if (isfinite(r->max_utilization))
        cs_atomic_printf(f, err, "| max utilization | %.4g (rod %lld)%s |\n", r->max_utilization,
                         (long long)r->max_utilization_rod, r->max_utilization > 1 ? " **above 1**" : "");
    else cs_atomic_printf(f, err, "| max utilization | no yield stress in the materials |\n");
    cs_atomic_printf(f, err, "| applied load | (%.6g, %.6g, %.6g) N |\n| sum of reactions | (%.6g, %.6g, %.6g) N |\n",
                     r->load_total[0], r->load_total[1], r->load_total[2], r->reaction_sum[0], r->reaction_sum[1],
                     r->reaction_sum[2]);
    if (r->has_ramp) {
        static const char *const ends[] = {"critical point", "stress limit", "largest load factor", "step limit"};
        cs_atomic_printf(f, err, "| load ramp | %s at load factor %.6g (last stable %.6g) |\n", ends[r->ramp.end],
                         r->ramp.lambda_critical, r->ramp.lambda_stable);
    }
    cs_atomic_printf(f, err, "\n## Support reactions\n\n| joint | type | force (N) | moment (N m) |\n|---|---|---|---|\n");
    for (int64_t k = 0; k < nsup; ++k) {
        const double *re = r->reactions + 6 * k;
        cs_atomic_printf(f, err, "| %lld | %s | (%.4g, %.4g, %.4g) | (%.4g, %.4g, %.4g) |\n", (long long)sup[k].joint,
                         support_names[sup[k].kind], re[0], re[1], re[2], re[3], re[4], re[5]);
    }
    if (isfinite(r->max_utilization)) {
        cs_atomic_printf(f, err, "\n## Utilization per rod\n\n| rod | utilization |\n|---|---|\n");
        for (int64_t k = 0; k < cs_linkage_nrods(lk); ++k)
            if (isfinite(r->rod_utilization[k]))
                cs_atomic_printf(f, err, "| %lld | %.4g%s |\n", (long long)k, r->rod_utilization[k],
                                 r->rod_utilization[k] > 1 ? " **above 1**" : "");
    }
    if (r->nmodes > 0) {
        cs_atomic_printf(f, err, "\n## Most compliant modes\n\n| mode | frequency (Hz) |\n|---|---|\n");
        for (int k = 0; k < r->nmodes; ++k) cs_atomic_printf(f, err, "| %d | %.6g |\n", k + 1, r->mode_hz[k]);
    }
    return cs_atomic_commit(&f, err);
}

cs_status cs_analysis_report_write(const char *json_path, const char *md_path, const char *input, const char *loads,
                                   const cs_linkage *lk, const cs_linkage_support *supports, int64_t nsupports,
                                   const cs_analysis_result *res, cs_error *err)
{
    cs_status st = write_json(json_path, input, loads, lk, supports, nsupports, res, err);
    return st == CS_OK ? write_md(md_path, input, loads, lk, supports, nsupports, res, err) : st;
}
