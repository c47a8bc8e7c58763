/* What `cshell optimize` reports: deviations, stress, report.json, report.md, history.csv,
 * pictures and the objective plot (see cli/optimize_report.h, docs/cli.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/plot.h"
#include "commands.h"
#include "optimize_report.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Percentile p (0..100) of sorted v (n ≥ 1), linear between order statistics. */
static double percentile(const double *v, int64_t n, double p)
{
    double r = p / 100 * (double)(n - 1);
    int64_t i = (int64_t)floor(r);
    if (i >= n - 1) return v[n - 1];
    return v[i] + (r - (double)i) * (v[i + 1] - v[i]);
}

/* Per rod vertex: the distance to the mesh, or without one that of the nearest joint's deviation. */
static cs_status vertex_deviations(cs_linkage *lk, const cs_trimesh *mesh, const double *joints, const double *dev,
                                   double l0, double *out, cs_error *err)
{
    int64_t k = 0, nj = cs_linkage_njoints(lk);
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        const double *x = cs_linkage_segment_state(lk, s);
        for (int64_t v = 0; v < cs_rod_nvertices(cs_linkage_segment_rod(lk, s)); ++v, ++k) {
            if (mesh) {
                cs_trimesh_hit hit;
                cs_status st = cs_trimesh_closest(mesh, x + 3 * v, &hit, err);
                if (st != CS_OK) return st;
                out[k] = sqrt(hit.sqdist) / l0;
                continue;
            }
            double best = INFINITY;
            for (int64_t j = 0; j < nj; ++j) {
                double d = 0;
                for (int c = 0; c < 3; ++c) d += (x[3 * v + c] - joints[3 * j + c]) * (x[3 * v + c] - joints[3 * j + c]);
                if (d < best) best = d, out[k] = dev[j] / l0;
            }
        }
    }
    return CS_OK;
}

cs_status cs_opt_measure_state(cs_linkage *lk, const cs_target *t, const cs_trimesh *mesh, double l0,
                                const cs_stress_material *materials, cs_opt_measure *m, cs_error *err)
{
    int64_t nj = cs_linkage_njoints(lk), nv = cs_linkage_von_mises_count(lk);
    const double *q = cs_linkage_state(lk);
    double *joints = cs_malloc(sizeof(double) * (size_t)(3 * nj)), *dev = cs_malloc(sizeof(double) * (size_t)nj);
    m->vertex_deviation = cs_malloc(sizeof(double) * (size_t)nv);
    m->vertex_stress = cs_malloc(sizeof(double) * (size_t)nv);
    cs_status st = joints && dev && m->vertex_deviation && m->vertex_stress
                       ? CS_OK
                       : cs_error_set(err, CS_ERR_NOMEM, "optimize: out of memory");
    for (int64_t j = 0; st == CS_OK && j < nj; ++j)
        for (int c = 0; c < 3; ++c) joints[3 * j + c] = q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c];
    if (st == CS_OK) st = cs_target_deviations(t, joints, dev, err);
    if (st == CS_OK) {
        double s2 = 0;
        for (int64_t j = 0; j < nj; ++j) s2 += dev[j] * dev[j];
        m->rms_deviation = sqrt(s2 / (double)nj) / l0;
        st = vertex_deviations(lk, mesh, joints, dev, l0, m->vertex_deviation, err);
        qsort(dev, (size_t)nj, sizeof *dev, cmp_double);
        m->max_deviation = dev[nj - 1] / l0;
        static const double p[5] = {5, 25, 50, 75, 95};
        for (int k = 0; k < 5; ++k) m->percentiles[k] = percentile(dev, nj, p[k]) / l0;
    }
    if (st == CS_OK) st = cs_linkage_von_mises(lk, q, materials, m->vertex_stress, &m->max_von_mises, err);
    m->alpha = q[cs_linkage_average_angle_index(lk)];
    m->section = materials && cs_linkage_nsegments(lk) > 0 ? materials[0].section : NULL;
    cs_free(joints), cs_free(dev);
    if (st != CS_OK) cs_opt_measure_free(m);
    return st;
}

void cs_opt_measure_free(cs_opt_measure *m)
{
    cs_free(m->vertex_deviation), cs_free(m->vertex_stress);
    m->vertex_deviation = m->vertex_stress = NULL;
}

cs_status cs_opt_pictures(cs_linkage *lk, const cs_opt_measure *m, const char *which, const char *path_dev,
                          const char *path_stress, cs_error *err)
{
    char title[96], sub[200];
    cs_linkage_picture_def d = cs_linkage_picture_def_default();
    snprintf(title, sizeof title, "%s design, deployed", which);
    snprintf(sub, sizeof sub, "max deviation %.3g %% of the diagonal, rms %.3g %%, average angle %.2f deg",
             100 * m->max_deviation, 100 * m->rms_deviation, m->alpha / CS_DEG);
    d.title = title, d.subtitle = sub, d.section = m->section;
    d.scalar_label = "distance to the target (% of the deployed diagonal)";
    d.scalar_unit = 0.01, d.scalar_floor = 1e-4;
    cs_status st = cs_linkage_picture_png(path_dev, lk, m->vertex_deviation, &d, err);
    if (st != CS_OK) return st;
    snprintf(sub, sizeof sub, "elastic energy %.4g J, max von Mises %.4g MPa", m->ev.energy, m->max_von_mises * 1e-6);
    d = cs_linkage_picture_def_default();
    d.title = title, d.subtitle = sub, d.section = m->section;
    return cs_linkage_picture_png(path_stress, lk, m->vertex_stress, &d, err);
}

/* ---------------------------------------------------------------------------------- */
/* report.json */

static void json_state(cs_atomic_file *f, cs_error *err, const char *key, const cs_opt_measure *m, double yield,
                       bool comma)
{
    cs_atomic_printf(f, err, "  \"%s\": {\n", key);
    cs_cli_json_number(f, err, "objective", m->ev.objective, true);
    cs_cli_json_number(f, err, "energy", m->ev.energy, true);
    cs_cli_json_number(f, err, "energy_term", m->ev.energy_term, true);
    cs_cli_json_number(f, err, "target_term", m->ev.target_term, true);
    cs_cli_json_number(f, err, "regularization", m->ev.regularization, true);
    cs_cli_json_number(f, err, "max_deviation", m->max_deviation, true);
    cs_cli_json_number(f, err, "rms_deviation", m->rms_deviation, true);
    static const char *const names[5] = {"deviation_p5", "deviation_p25", "deviation_p50", "deviation_p75",
                                         "deviation_p95"};
    for (int k = 0; k < 5; ++k) cs_cli_json_number(f, err, names[k], m->percentiles[k], true);
    cs_cli_json_number(f, err, "max_von_mises", m->max_von_mises, true);
    cs_cli_json_number(f, err, "max_stress_ratio", m->max_von_mises / yield, true); /* null without a yield stress */
    cs_cli_json_number(f, err, "min_flat_angle_deg", m->min_flat_angle / CS_DEG, true);
    cs_cli_json_number(f, err, "alpha_deg", m->alpha / CS_DEG, false);
    cs_atomic_printf(f, err, "  }%s\n", comma ? "," : "");
}

cs_status cs_opt_write_report_json(const char *path, const cs_opt_summary *s, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.optimize-report/1\",\n");
    cs_cli_json_string(f, err, "design", s->design);
    cs_cli_json_string(f, err, "target", s->target);
    cs_cli_json_string(f, err, "method", s->method);
    cs_cli_json_string(f, err, "status", s->status);
    cs_cli_json_string(f, err, "message", s->message);
    cs_atomic_printf(f, err, "  \"iterations\": %lld,\n  \"equilibrium_solves\": %lld,\n  \"failed_evaluations\": %lld,\n"
                     "  \"newton_iterations\": %lld,\n  \"seconds\": %.6g,\n", (long long)s->iterations,
                     (long long)s->evaluations, (long long)s->failed_evaluations, (long long)s->newton_iterations,
                     s->seconds);
    cs_atomic_printf(f, err, "  \"length_scale\": %.17g,\n  \"energy0\": %.17g,\n  \"weights\": {\n", s->l0, s->E0);
    cs_cli_json_number(f, err, "target", s->w_target, true);
    cs_cli_json_number(f, err, "fairness", s->w_fairness, true);
    cs_cli_json_number(f, err, "curvature", s->w_curvature, true);
    cs_cli_json_number(f, err, "attraction", s->attraction, true);
    cs_cli_json_number(f, err, "min_angle_deg", s->min_angle / CS_DEG, false);
    cs_atomic_printf(f, err, "  },\n");
    if (isfinite(s->yield_stress)) cs_atomic_printf(f, err, "  \"yield_stress\": %.17g,\n", s->yield_stress);
    if (isfinite(s->max_stress_fraction))
        cs_atomic_printf(f, err, "  \"max_stress_fraction\": %.17g,\n  \"stress_exponent\": %.17g,\n",
                         s->max_stress_fraction, s->stress_exponent);
    else
        cs_atomic_printf(f, err, "  \"max_stress_fraction\": null,\n");
    json_state(f, err, "initial", s->initial, s->yield_stress, true);
    json_state(f, err, "final", s->final, s->yield_stress, false);
    cs_atomic_printf(f, err, "}\n");
    return cs_atomic_commit(&f, err);
}

/* ---------------------------------------------------------------------------------- */
/* report.md */

static double pct(double a, double b) { return b != 0 ? 100 * a / b : NAN; }

cs_status cs_opt_write_report_md(const char *path, const cs_opt_summary *s, char **text, cs_error *err)
{
    const cs_opt_measure *i = s->initial, *f = s->final;
    char yield[160] = "";
    if (isfinite(s->yield_stress))
        snprintf(yield, sizeof yield, "| max von Mises / yield stress | %.4g | %.4g | |\n",
                 i->max_von_mises / s->yield_stress, f->max_von_mises / s->yield_stress);
    size_t cap = 4096;
    char *t = cs_malloc(cap);
    if (!t) return cs_error_set(err, CS_ERR_NOMEM, "optimize: out of memory");
    int n = snprintf(t, cap,
        "| | initial | optimized | optimized / initial |\n|---|---|---|---|\n"
        "| max deviation (%% of diagonal) | %.4g | %.4g | %.2f %% |\n"
        "| rms deviation (%% of diagonal) | %.4g | %.4g | %.2f %% |\n"
        "| elastic energy (J) | %.6g | %.6g | %.2f %% |\n"
        "| objective | %.6g | %.6g | %.2f %% |\n"
        "| max von Mises (MPa) | %.4g | %.4g | %.2f %% |\n%s"
        "| deployed angle (deg) | %.3f | %.3f | |\n"
        "| smallest flat angle (deg) | %.3f | %.3f | |\n\n"
        "| deviation percentile (%% of diagonal) | 5 | 25 | 50 | 75 | 95 |\n|---|---|---|---|---|---|\n"
        "| initial | %.3g | %.3g | %.3g | %.3g | %.3g |\n| optimized | %.3g | %.3g | %.3g | %.3g | %.3g |\n",
        100 * i->max_deviation, 100 * f->max_deviation, pct(f->max_deviation, i->max_deviation),
        100 * i->rms_deviation, 100 * f->rms_deviation, pct(f->rms_deviation, i->rms_deviation), i->ev.energy,
        f->ev.energy, pct(f->ev.energy, i->ev.energy), i->ev.objective, f->ev.objective,
        pct(f->ev.objective, i->ev.objective), i->max_von_mises * 1e-6, f->max_von_mises * 1e-6,
        pct(f->max_von_mises, i->max_von_mises), yield, i->alpha / CS_DEG, f->alpha / CS_DEG, i->min_flat_angle / CS_DEG,
        f->min_flat_angle / CS_DEG, 100 * i->percentiles[0], 100 * i->percentiles[1], 100 * i->percentiles[2],
        100 * i->percentiles[3], 100 * i->percentiles[4], 100 * f->percentiles[0], 100 * f->percentiles[1],
        100 * f->percentiles[2], 100 * f->percentiles[3], 100 * f->percentiles[4]);
    if (n < 0 || (size_t)n >= cap) {
        cs_free(t);
        return cs_error_set(err, CS_ERR_NUMERIC, "optimize: report table too long");
    }
    cs_atomic_file *out = cs_atomic_open(path, err);
    if (!out) {
        cs_free(t);
        return err->status;
    }
    cs_atomic_printf(out, err, "# Design optimization of %s\n\nTarget: %s. Method %s, %s after %lld iterations "
                     "(%lld equilibrium solves, %.1f s): %s.\n\n%s\nDeviations are distances of the deployed "
                     "joints to the target, as percentages of the initial deployed bounding-box diagonal "
                     "(%.4g m); the last column is the thesis' Table 3.2 (tgt. fit., final energy, final "
                     "objective).\n", s->design, s->target, s->method, s->status, (long long)s->iterations,
                     (long long)s->evaluations, s->seconds, s->message, t, s->l0);
    if (isfinite(s->max_stress_fraction))
        cs_atomic_printf(out, err, "\nStress limit: the p-norm (p = %g) of the deployed von Mises stress, an upper "
                         "bound of its maximum, at most %g of the yield stress (%.4g MPa).\n", s->stress_exponent,
                         s->max_stress_fraction, s->yield_stress * 1e-6);
    cs_status st = cs_atomic_commit(&out, err);
    if (st == CS_OK && text) *text = t;
    else cs_free(t);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* history.csv and the plot */

cs_status cs_opt_write_history(const char *path, const cs_design_optimize_row *rows, int64_t n, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "iteration,objective,energy_term,target_term,regularization,energy,constraint,"
                     "min_flat_angle_deg,alpha_deg,step,equilibrium_solves,newton_iterations,seconds\n");
    for (int64_t k = 0; k < n; ++k) {
        const cs_design_optimize_row *r = &rows[k];
        cs_atomic_printf(f, err, "%lld,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.10g,%.10g,%.6g,%lld,%lld,%.4f\n",
                         (long long)r->iteration, r->objective, r->energy_term, r->target_term, r->regularization,
                         r->energy, r->constraint, r->min_angle / CS_DEG, r->alpha / CS_DEG, r->step,
                         (long long)r->evaluations, (long long)r->newton_iterations, r->seconds);
    }
    return cs_atomic_commit(&f, err);
}

cs_status cs_opt_write_plot(const char *path, const cs_design_optimize_row *rows, int64_t n, cs_error *err)
{
    double *v = cs_malloc(sizeof(double) * (size_t)(5 * (n ? n : 1)));
    if (!v) return cs_error_set(err, CS_ERR_NOMEM, "optimize: out of memory");
    double *x = v, *J = v + n, *E = J + n, *T = E + n, *R = T + n;
    for (int64_t k = 0; k < n; ++k)
        x[k] = (double)rows[k].iteration, J[k] = rows[k].objective, E[k] = rows[k].energy_term,
        T[k] = rows[k].target_term, R[k] = rows[k].regularization;
    cs_plot_series s[4] = {
        {"objective J", n, x, J, {0.1, 0.1, 0.1}, false},
        {"E / E0", n, x, E, {0.85, 0.33, 0.1}, false},
        {"target term", n, x, T, {0.0, 0.45, 0.7}, false},
        {"regularization", n, x, R, {0.0, 0.6, 0.5}, false},
    };
    cs_plot_def d = cs_plot_def_default();
    d.title = "design optimization", d.xlabel = "iteration", d.ylabel = "value", d.log_y = true;
    cs_status st = cs_plot_png(path, s, 4, &d, err);
    cs_free(v);
    return st;
}
