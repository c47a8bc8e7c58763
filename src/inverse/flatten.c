/* The planarization stage of inverse design as one call (see include/cshell/flatten.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cshell/flatten.h"
#include "cshell/section.h"

cs_flatten_def cs_flatten_def_default(void)
{
    return (cs_flatten_def){.plan = cs_planarize_def_default(), .opt = cs_planarize_opt_def_default(),
                            .young = 26e9, .poisson = 0.28, .density = 1900, .width = 0.010, .thickness = 0.0015,
                            .control_points = 1, .edges_per_segment = 10, .name = "surface", .log = NULL,
                            .log_ctx = NULL, .on_iteration = NULL, .iteration_ctx = NULL};
}

static void say(const cs_flatten_def *d, const char *fmt, ...)
{
    if (!d->log) return;
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    d->log(d->log_ctx, line);
}

/* The beams' edge properties from the material and the rectangular section. */
static cs_status beam_props(const cs_flatten_def *d, cs_rod_edge_props *out, cs_error *err)
{
    if (!(d->young > 0 && d->width > 0 && d->thickness > 0 && d->density > 0 && d->poisson > -1 && d->poisson <= 0.5))
        return cs_error_set(err, CS_ERR_INVALID, "flatten: the beams' material or section is not valid");
    cs_section_def sd = cs_section_def_default();
    sd.kind = CS_SECTION_RECTANGLE, sd.width = d->width, sd.height = d->thickness;
    cs_section *sec = cs_section_create(&sd, err);
    if (!sec) return err->status;
    double E = d->young;
    *out = cs_rod_edge_props_from_section(cs_section_properties(sec), E, E / (2 * (1 + d->poisson)), d->density);
    cs_section_destroy(&sec);
    return CS_OK;
}

static void say_measures(const cs_flatten_def *d, const char *when, const cs_planarize_metrics *m)
{
    say(d, "%s: segment length deviation max %.3f %%, mean %.3f %%; residual force per joint max %.4g N, "
        "mean %.4g N (torque %.4g N m); flat opening angles %.2f .. %.2f deg; mean opening on the surface %.2f deg",
        when, 100 * m->length_dev_max, 100 * m->length_dev_mean, m->force_max, m->force_mean, m->torque,
        m->flat_angle_min / CS_DEG, m->flat_angle_max / CS_DEG, m->deployed_angle_mean / CS_DEG);
}

/* The admissibility check (design note; thesis Fig. 3.19). */
static void assess(const cs_flatten_def *d, cs_flatten_result *r)
{
    const cs_angle_stats *s = &r->angles;
    double lo = fmin(s->min, r->m1.flat_angle_min) / CS_DEG, hi = fmax(s->max, r->m1.flat_angle_max) / CS_DEG;
    r->lengths_kept = r->m1.length_dev_max <= CS_FLATTEN_MAX_LENGTH_DEV;
    r->angles_inside = lo >= CS_FLATTEN_MIN_ANGLE_DEG && hi <= 180 - CS_FLATTEN_MIN_ANGLE_DEG &&
                       r->m1.min_constraint > 0;
    r->verdict[0] = '\0';
    if (r->lengths_kept && r->angles_inside) return;
    size_t n = 0, cap = sizeof r->verdict;
    if (!r->lengths_kept)
        n += (size_t)snprintf(r->verdict + n, cap - n, "segment lengths not kept: deviation up to %.2f %% (bound %.0f %%); ",
                              100 * r->m1.length_dev_max, 100 * CS_FLATTEN_MAX_LENGTH_DEV);
    if (!r->angles_inside && n < cap)
        n += (size_t)snprintf(r->verdict + n, cap - n, "flat opening angles %.2f .. %.2f deg reach the admissible range "
                              "[%.0f, %.0f] deg%s; ", lo, hi, CS_FLATTEN_MIN_ANGLE_DEG, 180 - CS_FLATTEN_MIN_ANGLE_DEG,
                              r->m1.min_constraint > 0 ? "" : " (a quadrilateral collapsed)");
    if (n < cap)
        snprintf(r->verdict + n, cap - n, "likely cause: too much Gaussian curvature for the %lld x %lld grid; try fewer "
                 "rows and columns%s", (long long)d->plan.rows, (long long)d->plan.cols,
                 d->plan.topology == CS_PLAN_ISOLINES ? " or topology b" : " or topology a");
}

/* A stage's failure: its message prefixed. */
static cs_status fail(cs_error *err, cs_status st, const char *prefix)
{
    char msg[CS_ERROR_MSG_LEN];
    snprintf(msg, sizeof msg, "%s", err->message);
    return cs_error_set(err, st, "%s%s", prefix, msg);
}

cs_status cs_flatten(const cs_surface *s, const cs_flatten_def *d, cs_flatten_result *r, cs_error *err)
{
    CS_ASSERT(s && d && r);
    memset(r, 0, sizeof *r);
    r->stage = CS_FLATTEN_SETUP;
    const char *name = d->name ? d->name : "surface";
    char prefix[300];
    snprintf(prefix, sizeof prefix, "%s: ", name);
    cs_planarize_def def = d->plan;
    cs_status st = beam_props(d, &def.props, err);
    if (st == CS_OK && !(r->p = cs_planarize_create(s, &def, err))) st = err->status;
    if (st != CS_OK) return fail(err, st, prefix);
    int64_t n = cs_planarize_nvars(r->p);
    if (!(r->x = cs_malloc(sizeof(double) * (size_t)n))) return cs_error_set(err, CS_ERR_NOMEM, "%sout of memory", prefix);
    double *x = r->x;
    memcpy(x, cs_planarize_initial(r->p), sizeof(double) * (size_t)n);
    say(d, "%s: topology %s, %lld x %lld grid: %lld joints, %lld curves, %lld segments, %lld quadrilaterals; mean "
        "curve length on the surface %.4g m", name, cs_plan_topology_name(d->plan.topology), (long long)d->plan.rows,
        (long long)d->plan.cols, (long long)cs_planarize_njoints(r->p), (long long)cs_planarize_ncurves(r->p),
        (long long)cs_planarize_nedges(r->p), (long long)cs_planarize_nquads(r->p), cs_planarize_length_scale(r->p));
    r->stage = CS_FLATTEN_INITIAL;
    st = cs_planarize_eval(r->p, x, &r->t0, NULL, err);
    if (st == CS_OK) st = cs_planarize_measure(r->p, x, &r->m0, err);
    if (st != CS_OK) {
        char pre[400];
        snprintf(pre, sizeof pre, "%sthe initial layout cannot be evaluated: ", prefix);
        return fail(err, st, pre);
    }
    say_measures(d, "before", &r->m0);
    r->stage = CS_FLATTEN_SOLVE;
    st = cs_planarize_solve_watched(r->p, &d->opt, d->on_iteration, d->iteration_ctx, x, &r->rep, err);
    if (st < 0 && r->rep.status != CS_OPT_ERROR) return st;
    r->stage = CS_FLATTEN_FINAL;
    if ((st = cs_planarize_eval(r->p, x, &r->t1, NULL, err)) != CS_OK ||
        (st = cs_planarize_measure(r->p, x, &r->m1, err)) != CS_OK)
        return fail(err, st, "the optimized layout cannot be evaluated: ");
    say(d, "%s: %s after %lld iterations (%lld evaluations, %.2f s): E %.6g -> %.6g (len %.4g, alpha %.4g, eq %.4g, "
        "bnd %.4g); %s", cs_opt_method_name(d->opt.method), cs_opt_status_name(r->rep.status),
        (long long)r->rep.iterations, (long long)r->rep.evaluations, r->rep.seconds, r->t0.total, r->t1.total, r->t1.len,
        r->t1.alpha, r->t1.eq, r->t1.bnd, r->rep.message);
    say_measures(d, "after", &r->m1);
    r->stage = CS_FLATTEN_LAYOUT;
    if ((st = cs_planarize_layout(r->p, x, d->control_points, &r->layout, err)) != CS_OK) return st;
    r->has_layout = true;
    cs_design_def opt = cs_design_def_default();
    opt.edges_per_segment = d->edges_per_segment, opt.oversample = 8;
    if ((st = cs_layout_opening_angles(&r->layout, &opt, CS_FLATTEN_BINS, &r->angles, err)) != CS_OK) return st;
    assess(d, r);
    r->stage = CS_FLATTEN_DONE;
    return CS_OK;
}

void cs_flatten_result_free(cs_flatten_result *r)
{
    if (!r) return;
    if (r->has_layout) cs_layout_free(&r->layout);
    cs_angle_stats_free(&r->angles);
    cs_free(r->x);
    cs_planarize_destroy(&r->p);
    memset(r, 0, sizeof *r);
}
