/* Structural analysis of a deployed linkage (see include/cshell/analysis.h). */
#include <math.h>
#include <string.h>

#include "cshell/analysis.h"

cs_analysis_def cs_analysis_def_default(void)
{
    cs_analysis_def d = {.loads = NULL, .nsupports = 0, .supports = NULL, .hold = CS_HOLD_LOCKED,
                         .materials = NULL, .yield_stress = NULL, .newton = cs_newton_def_default()};
    d.newton.max_iter = 200;
    d.newton.energy_tol = 0; /* converge on the forces: the reactions are read from the gradient */
    return d;
}

void cs_analysis_result_free(cs_analysis_result *r)
{
    if (!r) return;
    cs_free(r->vertex_displacement), cs_free(r->joint_displacement), cs_free(r->reactions);
    cs_free(r->vertex_stress), cs_free(r->vertex_utilization), cs_free(r->rod_utilization), cs_free(r->mode_hz);
    cs_free(r->supports), cs_free(r->fixed), cs_free(r->q0), cs_free(r->ghost);
    cs_linkage_snapshot_destroy(&r->deployed);
    memset(r, 0, sizeof *r);
}

static int64_t ghost_size(const cs_linkage *lk)
{
    int64_t total = 0;
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) total += cs_rod_nvars(cs_linkage_segment_rod(lk, s));
    return total;
}

static cs_status alloc_result(const cs_linkage *lk, int64_t nsupports, cs_analysis_result *r, cs_error *err)
{
    size_t nvm = (size_t)cs_linkage_von_mises_count(lk), n = (size_t)cs_linkage_nvars(lk);
    r->vertex_displacement = cs_calloc(nvm, sizeof(double));
    r->vertex_stress = cs_calloc(nvm, sizeof(double));
    r->vertex_utilization = cs_calloc(nvm, sizeof(double));
    r->joint_displacement = cs_calloc((size_t)cs_linkage_njoints(lk), sizeof(double));
    r->rod_utilization = cs_calloc((size_t)cs_linkage_nrods(lk), sizeof(double));
    r->reactions = cs_calloc(6 * (size_t)(nsupports > 0 ? nsupports : 1), sizeof(double));
    r->supports = cs_calloc((size_t)(nsupports > 0 ? nsupports : 1), sizeof *r->supports);
    r->fixed = cs_calloc(n, sizeof(bool));
    r->q0 = cs_calloc(n, sizeof(double));
    r->ghost = cs_calloc((size_t)ghost_size(lk), sizeof(double));
    if (!r->vertex_displacement || !r->vertex_stress || !r->vertex_utilization || !r->joint_displacement ||
        !r->rod_utilization || !r->reactions || !r->supports || !r->fixed || !r->q0 || !r->ghost)
        return cs_error_set(err, CS_ERR_NOMEM, "analysis: out of memory");
    return CS_OK;
}

void cs_linkage_vertex_motion(const cs_linkage *lk, const double *base, double *motion)
{
    int64_t o = 0, ov = 0;
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        const double *x = cs_linkage_segment_state(lk, s);
        for (int64_t v = 0; v < cs_rod_nvertices(rod); ++v, ++ov) {
            double d2 = 0;
            for (int c = 0; c < 3; ++c) d2 += (x[3 * v + c] - base[o + 3 * v + c]) * (x[3 * v + c] - base[o + 3 * v + c]);
            motion[ov] = sqrt(d2);
        }
        o += cs_rod_nvars(rod);
    }
}

/* Segment and vertex of the largest of values (cs_linkage_von_mises order). */
static double argmax(const cs_linkage *lk, const double *values, int64_t *seg, int64_t *vertex)
{
    double best = -INFINITY;
    for (int64_t s = 0, o = 0; s < cs_linkage_nsegments(lk); ++s)
        for (int64_t v = 0; v < cs_rod_nvertices(cs_linkage_segment_rod(lk, s)); ++v, ++o)
            if (values[o] > best) best = values[o], *seg = s, *vertex = v;
    return best;
}

/* The supports given, or every joint the linkage pins, fixed. */
static cs_status supports_of(const cs_linkage *lk, const cs_analysis_def *def, cs_analysis_result *r, cs_error *err)
{
    if (def->nsupports > 0) {
        memcpy(r->supports, def->supports, sizeof *r->supports * (size_t)def->nsupports);
        r->nsupports = def->nsupports;
        return CS_OK;
    }
    const bool *lf = cs_linkage_fixed(lk);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        if (lf[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P])
            r->supports[r->nsupports++] = (cs_linkage_support){j, CS_SUPPORT_FIXED, {0, 0, 0}};
    if (r->nsupports == 0) return cs_error_set(err, CS_ERR_INVALID, "supports: none given and the linkage pins no joint");
    r->default_supports = true;
    return CS_OK;
}

/* The deployed state (reference of the displacements), the mask, the hold and the loads. */
static cs_status setup(cs_linkage *lk, const cs_analysis_def *def, cs_analysis_result *r, cs_error *err)
{
    int64_t n = cs_linkage_nvars(lk), ns = cs_linkage_nsegments(lk);
    int64_t nsup = def->nsupports > 0 ? def->nsupports : cs_linkage_njoints(lk);
    cs_status st = alloc_result(lk, nsup, r, err);
    if (st != CS_OK) return st;
    for (int64_t s = 0, o = 0; s < ns; o += cs_rod_nvars(cs_linkage_segment_rod(lk, s)), ++s)
        memcpy(r->ghost + o, cs_linkage_segment_state(lk, s),
               sizeof(double) * (size_t)cs_rod_nvars(cs_linkage_segment_rod(lk, s)));
    memcpy(r->q0, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    st = cs_linkage_von_mises(lk, r->q0, def->materials, NULL, &r->deployed_max_stress, err);
    if (st == CS_OK) st = supports_of(lk, def, r, err);
    if (st == CS_OK) st = cs_linkage_support_mask(lk, r->nsupports, r->supports, def->hold, r->fixed, err);
    /* the sliding planes of the supports, the charts of the tilted ones (cshell/linkage_loads.h) */
    int64_t nsl = 0;
    cs_linkage_sliding sliding[r->nsupports > 0 ? r->nsupports : 1];
    for (int64_t k = 0; k < r->nsupports; ++k)
        if (r->supports[k].kind == CS_SUPPORT_SLIDING)
            sliding[nsl++] = (cs_linkage_sliding){r->supports[k].joint, {r->supports[k].normal[0],
                                                  r->supports[k].normal[1], r->supports[k].normal[2]}};
    cs_linkage_loads L = *def->loads;
    L.nsliding = nsl, L.sliding = sliding;
    r->hold_torque = NAN;
    if (st == CS_OK && def->hold == CS_HOLD_TORQUE) {
        st = cs_linkage_torque(lk, r->q0, &L.hold_torque, err);
        r->hold_torque = L.hold_torque;
    }
    if (st == CS_OK) st = cs_linkage_set_loads(lk, &L, err);
    if (st == CS_OK && !(r->deployed = cs_linkage_snapshot_create(lk, err))) st = err->status;
    return st;
}

/* At equilibrium a support supplies what the body does not balance: R = ∂Π/∂x on its fixed
 * variables; a sliding support's along its oriented normal d, g_x,a d on its slot a (in the
 * joint's chart for a tilted plane: d · g_q, cshell/linkage_loads.h). g: the model's gradient. */
static void collect_reactions(cs_linkage *lk, const double *g, cs_analysis_result *res)
{
    const cs_linkage_support *sup = res->supports;
    for (int64_t k = 0; k < res->nsupports; ++k) {
        double *r = res->reactions + 6 * k, d[3];
        int64_t i = cs_linkage_joint_var(lk, sup[k].joint);
        if (sup[k].kind == CS_SUPPORT_SLIDING) {
            int a = cs_linkage_sliding_slot(sup[k].normal, d);
            for (int c = 0; c < 3; ++c) r[c] = g[i + CS_LINKAGE_P + a] * d[c] + 0.0; /* + 0: no −0 */
        }
        for (int c = 0; c < 3; ++c) {
            if (sup[k].kind != CS_SUPPORT_SLIDING && res->fixed[i + CS_LINKAGE_P + c]) r[c] = g[i + CS_LINKAGE_P + c];
            if (res->fixed[i + CS_LINKAGE_OMEGA + c]) r[3 + c] = g[i + CS_LINKAGE_OMEGA + c];
            res->reaction_sum[c] += r[c];
        }
    }
    cs_linkage_load_resultant(lk, res->load_total);
}

/* The figures of lk's accepted (loaded) state; g: the gradient there. */
static cs_status collect(cs_linkage *lk, const cs_analysis_def *def, const double *g, cs_analysis_result *res,
                         cs_error *err)
{
    const double *q = cs_linkage_state(lk);
    res->energy = cs_linkage_energy(lk, q, NULL);
    res->load_energy = cs_linkage_load_energy(lk, q);
    cs_linkage_vertex_motion(lk, res->ghost, res->vertex_displacement);
    res->max_displacement = argmax(lk, res->vertex_displacement, &res->max_displacement_segment,
                                   &res->max_displacement_vertex);
    res->max_joint_displacement = -1;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        int64_t i = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P;
        double d2 = 0;
        for (int c = 0; c < 3; ++c) d2 += (q[i + c] - res->q0[i + c]) * (q[i + c] - res->q0[i + c]);
        res->joint_displacement[j] = sqrt(d2);
        if (res->joint_displacement[j] > res->max_joint_displacement)
            res->max_joint_displacement = res->joint_displacement[j], res->max_joint = j;
    }
    collect_reactions(lk, g, res);
    cs_status st = cs_linkage_von_mises(lk, q, def->materials, res->vertex_stress, NULL, err);
    if (st != CS_OK) return st;
    res->max_stress = argmax(lk, res->vertex_stress, &res->max_stress_segment, &res->max_stress_vertex);
    cs_linkage_segment_info info;
    cs_linkage_segment(lk, res->max_stress_segment, &info);
    res->max_stress_rod = info.rod;
    int64_t ns = cs_linkage_nsegments(lk);
    double none[ns > 0 ? ns : 1];
    for (int64_t s = 0; s < ns; ++s) none[s] = 0;
    const double *yield = def->yield_stress ? def->yield_stress : none;
    res->every_yield = true;
    res->min_yield = 0;
    for (int64_t s = 0; s < ns; ++s) {
        bool has = yield[s] > 0;
        res->every_yield &= has;
        if (has && (res->min_yield == 0 || yield[s] < res->min_yield)) res->min_yield = yield[s];
    }
    res->max_utilization = cs_linkage_utilization(lk, res->vertex_stress, yield, res->rod_utilization,
                                                  res->vertex_utilization);
    res->max_utilization_rod = -1, res->nrods = cs_linkage_nrods(lk);
    for (int64_t r = 0; r < res->nrods; ++r)
        if (isfinite(res->rod_utilization[r]) && res->rod_utilization[r] == res->max_utilization)
            res->max_utilization_rod = r;
    return CS_OK;
}

cs_status cs_linkage_analyze(cs_linkage *lk, const cs_analysis_def *def, cs_analysis_result *res, cs_error *err)
{
    CS_ASSERT(lk && def && res);
    memset(res, 0, sizeof *res);
    if (!def->loads) return cs_error_set(err, CS_ERR_INVALID, "analysis: no loads");
    if (!def->materials) return cs_error_set(err, CS_ERR_INVALID, "analysis: no materials");
    if (def->nsupports < 0 || (def->nsupports > 0 && !def->supports))
        return cs_error_set(err, CS_ERR_INVALID, "analysis: supports: %lld given without their array",
                            (long long)def->nsupports);
    cs_status st = setup(lk, def, res, err);
    if (st != CS_OK) return st;
    res->solved = true;
    cs_model m = cs_linkage_model(lk);
    cs_newton *s = cs_newton_create(&m, res->fixed, &def->newton, err);
    if (!s) return err->status;
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    st = q ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "analysis: out of memory");
    if (st == CS_OK) {
        memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
        st = cs_newton_solve(s, q, &res->newton, err);
    }
    if (st >= 0) {
        cs_error e2;
        cs_status rs = collect(lk, def, cs_newton_gradient(s), res, &e2);
        if (rs != CS_OK) *err = e2, st = rs;
    }
    cs_free(q);
    cs_newton_destroy(&s);
    return st;
}
