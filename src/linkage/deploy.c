/* Deployment by continuation in the average opening angle ᾱ (thesis §2.2, §3.4, Appendix A.1;
 * docs/equations.md "Deployment"; see include/cshell/deploy.h for the algorithm). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"

cs_deploy_def cs_deploy_def_default(void)
{
    cs_deploy_def d;
    memset(&d, 0, sizeof d);
    d.target_angle = NAN;
    d.delta_angle = 0.0;
    d.steps = 40;
    d.predictor = true;
    /* Measured (make bench, CS_CURVATURE): Newton iterations / factorizations for weights 0, 0.9
     * and 1: nonuniform_linkage.obj 345/447, 240/351, 269/537; AsymmOverhanging 294/366, 259/367,
     * 290/482. At weight 1 the predicted point is often where these nearly singular states have
     * an indefinite Hessian, and the first iteration pays for shifted factorizations. */
    d.curvature_weight = 0.9;
    d.newton = cs_newton_def_default();
    /* Intermediate states only need to be accurate enough to report the deployment curve and to
     * start the next step on the right branch; the last step is polished to final_gtol_rel. On
     * nonuniform_linkage.obj, 1e-7 instead of 1e-8 leaves the per-step energies unchanged to 10
     * digits and the torques to 1e-6 and saves 3% of the iterations (the 10 x 10 graded grid: 86
     * -> 48); 1e-6 saves 9% more there but sends the 6-step deployment of the lattice_rbf example
     * onto another stable branch (tests/cli/deploy_examples.sh). */
    d.newton.gtol_rel = 1e-7;
    d.newton.max_iter = 1000; /* a step through a snap-through must walk to the new branch */
    d.final_gtol_rel = 1e-12;
    d.final_gtol_abs = 1e-13;
    d.perturbation = 0.0;
    return d;
}

/* The symmetry-breaking bump (cs_deploy_def.perturbation, unit amplitude): sin(πξ) sin(πη) on
 * the z coordinate of every free joint position and free rod vertex, (ξ, η) the position in the
 * joints' xy bounding box (a degenerate extent counts as the middle). */
static void build_bump(const cs_linkage *lk, const double *q, const bool *fixed, double *bump)
{
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk);
    memset(bump, 0, sizeof(double) * (size_t)n);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 2; ++c) {
            double v = q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c];
            lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
        }
    /* value at (x, y); free vertices outside the box (stubs) are clamped to its border (0) */
#define CS_BUMP_AT(px, py)                                                                        \
    (sin(CS_PI * (hi[0] > lo[0] ? fmin(fmax(((px) - lo[0]) / (hi[0] - lo[0]), 0.0), 1.0) : 0.5)) * \
     sin(CS_PI * (hi[1] > lo[1] ? fmin(fmax(((py) - lo[1]) / (hi[1] - lo[1]), 0.0), 1.0) : 0.5)))
    for (int64_t j = 0; j < nj; ++j) {
        int64_t v = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P;
        if (!fixed[v + 2]) bump[v + 2] = CS_BUMP_AT(q[v], q[v + 1]);
    }
    for (int64_t s = 0; s < ns; ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        /* free variables: vertices first, then θ; each joint end controls two vertices and one θ */
        int64_t ends = (info.joint_start >= 0) + (info.joint_end >= 0);
        int64_t nvfree = cs_rod_nvertices(rod) - 2 * ends;
        if (nvfree < 0 || 3 * nvfree + (cs_rod_nedges(rod) - ends) != info.nvars) continue; /* layout unknown */
        for (int64_t k = 0; k < nvfree; ++k) {
            int64_t v = info.var_offset + 3 * k;
            if (!fixed[v + 2]) bump[v + 2] = CS_BUMP_AT(q[v], q[v + 1]);
        }
    }
#undef CS_BUMP_AT
}

/* Diagonal of the joints' xy bounding box (the linkage's size for a relative bump). */
static double joint_box_diagonal(const cs_linkage *lk, const double *q)
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 2; ++c) {
            double v = q[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c];
            lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
        }
    double dx = hi[0] - lo[0], dy = hi[1] - lo[1];
    return isfinite(dx) && isfinite(dy) ? sqrt(dx * dx + dy * dy) : 0.0;
}

/* The ᾱ column of the full (upper-triangle) Hessian: col[i] = H[i, ib]. */
static void mixed_column(const cs_sparse *h, int64_t ib, double *col)
{
    memset(col, 0, sizeof(double) * (size_t)h->n);
    for (int64_t j = 0; j < h->n; ++j)
        for (int64_t k = h->colptr[j]; k < h->colptr[j + 1]; ++k) {
            int64_t i = h->rowind[k];
            if (j == ib) col[i] = h->values[k];
            else if (i == ib) col[j] = h->values[k];
        }
}

static double max_joint_z(const cs_linkage *lk, const double *q)
{
    double z0 = q[cs_linkage_joint_var(lk, 0) + 2], m = 0;
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) m = fmax(m, fabs(q[cs_linkage_joint_var(lk, j) + 2] - z0));
    return m;
}

static cs_status check_def(const cs_deploy_def *def, cs_error *err)
{
    if (def->steps < 1) return cs_error_set(err, CS_ERR_INVALID, "deploy: steps must be >= 1 (got %d)", def->steps);
    if (!isnan(def->target_angle) && !isfinite(def->target_angle))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: target_angle must be finite or NAN");
    if (!isfinite(def->delta_angle)) return cs_error_set(err, CS_ERR_INVALID, "deploy: delta_angle must be finite");
    if (!(def->curvature_weight >= 0 && def->curvature_weight <= 1))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: curvature_weight must be in [0, 1] (got %g)",
                            def->curvature_weight);
    if (!isfinite(def->perturbation)) return cs_error_set(err, CS_ERR_INVALID, "deploy: perturbation must be finite");
    if (!(isfinite(def->final_gtol_rel) && def->final_gtol_rel >= 0) ||
        !(isfinite(def->final_gtol_abs) && def->final_gtol_abs >= 0))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: final tolerances must be finite and >= 0");
    return CS_OK;
}

/* Newton from q; adds the report to the step record. */
static cs_status correct(cs_newton *solver, double *q, cs_newton_report *rep, cs_deploy_step *rec, cs_error *err)
{
    cs_status st = cs_newton_solve(solver, q, rep, err);
    rec->iterations += rep->iterations;
    rec->factorizations += rep->factorizations;
    rec->seconds_factor += rep->seconds_factor;
    rec->seconds_assembly += rep->seconds_assembly;
    return st;
}

/* Fill the record of a converged step from the accepted state q. */
static cs_status record_state(cs_linkage *lk, const double *q, const cs_deploy_def *def, cs_deploy_step *rec,
                              cs_error *err)
{
    rec->alpha_bar = q[cs_linkage_average_angle_index(lk)];
    rec->energy = cs_linkage_energy(lk, q, &rec->terms);
    rec->max_abs_z = max_joint_z(lk, q);
    cs_status st = cs_linkage_torque(lk, q, &rec->torque, err);
    rec->max_von_mises = NAN;
    if (st == CS_OK && def->materials) st = cs_linkage_von_mises(lk, q, def->materials, NULL, &rec->max_von_mises, err);
    return st;
}

/* State of one deployment, shared by its steps. */
typedef struct deploy_run {
    cs_linkage *lk;
    const cs_deploy_def *def;
    cs_newton *solver;
    int64_t n, ib;
    double *col, *y, *bump; /* n each: mixed column, tangent solve, unit bump */
    double *u, *t, *u1;     /* n each: predicted step, its curvature, the first-order step */
    double *snap;           /* the last converged state (csi_lk_snapshot_save) */
    double amp;             /* bump amplitude (m) */
    bool have_solve;        /* the solver's last factorization is at the converged state */
    bool stable;            /* ... and that state is stable */
    bool bumped;            /* a step with the initial bump has converged */
    double g0;              /* first gradient norm of the last corrector */
    double scale;           /* h |∂g_f/∂ᾱ| of the step (0 = unknown): its corrector's tolerance scale */
    int last_iterations;    /* Newton iterations of the last step's corrector */
    cs_newton_report rep;
} deploy_run;

static void add_bump(const deploy_run *r, double *q)
{
    for (int64_t i = 0; i < r->n; ++i) q[i] += r->amp * r->bump[i];
}

static double free_norm(const deploy_run *r, const double *v)
{
    const bool *fixed = cs_linkage_fixed(r->lk);
    double s = 0.0;
    for (int64_t i = 0; i < r->n; ++i) s += fixed[i] ? 0.0 : v[i] * v[i];
    return sqrt(s);
}

static double norm2(const double *v, int64_t n)
{
    double s = 0.0;
    for (int64_t i = 0; i < n; ++i) s += v[i] * v[i];
    return sqrt(s);
}

/* The second-order term of the path: with u = (∂x* / ∂ᾱ, 1) h, differentiating ∇_f E(x*(ᾱ), ᾱ) = 0
 * twice gives ½ h² ∂²x_f* / ∂ᾱ² = −½ H_ff⁻¹ D³E[u, u]_f (cs_linkage_gradient_curvature; the same
 * factorization). u += w c (w = def->curvature_weight), unless c is not small against u (far
 * from the path's Taylor regime, e.g. near a bifurcation). */
static cs_status add_curvature(deploy_run *r, const double *q, cs_error *err)
{
    const double *g = cs_newton_gradient(r->solver);
    cs_error e;
    cs_status st = cs_linkage_gradient_curvature(r->lk, q, g, r->u, r->t, &e);
    /* the term is skipped where it cannot be evaluated, but running out of memory is an error */
    if (st == CS_ERR_NOMEM) return cs_error_set(err, st, "%s", e.message);
    if (st != CS_OK) return CS_OK;
    for (int64_t i = 0; i < r->n; ++i) r->t[i] *= -0.5;
    if (cs_newton_solve_last(r->solver, r->t, r->y, NULL) != CS_OK) return CS_OK;
    if (!(norm2(r->y, r->n) <= 0.5 * norm2(r->u, r->n))) return CS_OK;
    for (int64_t i = 0; i < r->n; ++i) r->u[i] += r->def->curvature_weight * r->y[i];
    return CS_OK;
}

/* q ← the converged state advanced to ᾱ = abar along the tangent ∂x* / ∂ᾱ = −H_ff⁻¹ ∂²E/∂x_f∂ᾱ
 * (implicit function theorem; the solve reuses the converged state's unshifted factorization),
 * plus the path's curvature term (def->curvature_weight > 0, after the bumped first step, and not
 * after a step whose corrector needed at most one iteration: the tangent is enough there and the
 * term costs about one); r->u1 keeps the first-order step. Sets r->scale = |h| |∂²E/∂x_f∂ᾱ|, the
 * gradient the step would cause if x stayed. Returns whether a prediction was made (not after
 * an unstable state: no such factorization); *st gets an error of the curvature term (q then
 * unchanged). */
static bool predict(deploy_run *r, double *q, double abar, cs_status *st, cs_error *err)
{
    bool ok = false;
    double h = abar - q[r->ib];
    r->scale = 0.0;
    if (r->def->predictor && r->have_solve && r->stable) {
        mixed_column(cs_newton_hessian(r->solver), r->ib, r->col);
        r->scale = fabs(h) * free_norm(r, r->col);
        ok = cs_newton_solve_last(r->solver, r->col, r->y, NULL) == CS_OK;
    }
    if (ok) {
        for (int64_t i = 0; i < r->n; ++i) r->u[i] = -h * r->y[i];
        r->u[r->ib] = h;
        memcpy(r->u1, r->u, sizeof(double) * (size_t)r->n);
        if (r->def->curvature_weight > 0 && r->bumped && r->last_iterations > 1 &&
            (*st = add_curvature(r, q, err)) != CS_OK)
            return false;
        for (int64_t i = 0; i < r->n; ++i) q[i] += r->u[i];
    }
    q[r->ib] = abar;
    return ok;
}

/* The corrector's stopping rule: relative to the step's scale when known and wanted (the first
 * gradient would reward a poor prediction with a loose tolerance), else to its first gradient. */
static cs_status set_tolerance(deploy_run *r, bool use_scale, cs_error *err)
{
    const cs_newton_def *nd = &r->def->newton;
    if (use_scale && r->scale > 0)
        return cs_newton_set_stopping(r->solver, nd->max_iter, 0.0, fmax(nd->gtol_abs, nd->gtol_rel * r->scale), err);
    return cs_newton_set_stopping(r->solver, nd->max_iter, nd->gtol_rel, nd->gtol_abs, err);
}

/* q ← the converged state (restored exactly, frames included), moved by step when not NULL, at
 * ᾱ = abar. */
static void restart(deploy_run *r, double *q, const double *step, double abar)
{
    csi_lk_snapshot_restore(r->lk, r->snap, q);
    if (step)
        for (int64_t i = 0; i < r->n; ++i) q[i] += step[i];
    q[r->ib] = abar;
}

/* One step from the converged state q to ᾱ = abar: predict, correct (from the unpredicted state
 * when the prediction leads nowhere; from the first-order prediction with the first-gradient
 * tolerance when it ends on a saddle), leave a remaining saddle along the bump. On failure q and
 * the linkage's frames are back at the converged state, exactly. */
static cs_status step_to(deploy_run *r, double *q, double abar, cs_deploy_step *rec, cs_error *err)
{
    csi_lk_snapshot_save(r->lk, r->snap);
    cs_status st = CS_OK;
    bool predicted = predict(r, q, abar, &st, err);
    if (st != CS_OK) return st;
    if (!r->bumped) add_bump(r, q);
    st = set_tolerance(r, true, err);
    if (st != CS_OK) return st;
    st = correct(r->solver, q, &r->rep, rec, err);
    if (st != CS_OK && predicted) {
        /* the prediction left the basin (or the domain): correct from the converged state instead */
        restart(r, q, NULL, abar);
        if (!r->bumped) add_bump(r, q);
        st = correct(r->solver, q, &r->rep, rec, err);
    }
    if (st == CS_OK && !r->rep.stable && predicted && r->bumped) {
        /* A saddle where a branch has just lost stability: the curvature term follows that branch
         * faithfully, and the step's tolerance scale can stop Newton on it before its negative-
         * curvature steps leave it. Redo the step from the first-order prediction with the
         * tolerance relative to the first gradient, as Newton then finds the stable state (the
         * lattice_rbf example's second step). */
        restart(r, q, r->u1, abar);
        st = set_tolerance(r, false, err);
        if (st == CS_OK) st = correct(r->solver, q, &r->rep, rec, err);
    }
    r->g0 = r->rep.grad_norm0;
    r->last_iterations = rec->iterations;
    if (st == CS_OK && !r->rep.stable && r->amp != 0) {
        /* a saddle (typically the flat, symmetric state past buckling): push along the bump once */
        add_bump(r, q);
        st = correct(r->solver, q, &r->rep, rec, err);
        rec->escaped = true;
    }
    if (st != CS_OK) {
        csi_lk_snapshot_restore(r->lk, r->snap, q);
        return st;
    }
    r->have_solve = true, r->stable = r->rep.stable, r->bumped = true;
    return CS_OK;
}

/* The last step's polish: tighter tolerance relative to the step's scale (else to the first
 * gradient of its corrector, whose result already meets its own tolerance), with a bounded
 * budget. */
static cs_status polish(deploy_run *r, double *q, cs_deploy_step *rec, cs_error *err)
{
    const cs_deploy_def *def = r->def;
    int budget = def->newton.max_iter < 50 ? def->newton.max_iter : 50;
    double tol = fmax(def->final_gtol_abs, def->final_gtol_rel * (r->scale > 0 ? r->scale : r->g0));
    cs_status st = cs_newton_set_stopping(r->solver, budget, 0.0, tol, err);
    if (st != CS_OK) return st;
    st = correct(r->solver, q, &r->rep, rec, err);
    r->stable = r->rep.stable;
    /* A line search that can no longer decrease the energy, or a spent polishing budget, means the
     * tight tolerance is below what round-off allows, not a failure (these iterations only ever
     * lowered the energy). */
    if (st == CS_STALLED || st == CS_NOT_CONVERGED) {
        st = CS_OK;
        cs_error_clear(err);
    }
    return st;
}

cs_status cs_linkage_deploy(cs_linkage *lk, double *q, const cs_deploy_def *def, cs_deploy_step *steps,
                            cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    cs_error_clear(err);
    if (!lk || !q || !def) return cs_error_set(err, CS_ERR_INVALID, "deploy: NULL linkage, q or def");
    int64_t ib = cs_linkage_average_angle_index(lk), n = cs_linkage_nvars(lk);
    if (ib < 0) return cs_error_set(err, CS_ERR_INVALID, "deploy: the linkage is not in average-angle mode");
    cs_status st = check_def(def, err);
    if (st != CS_OK) return st;
    if (!cs_all_finite(q, (size_t)n)) return cs_error_set(err, CS_ERR_INVALID, "deploy: q contains NaN or Inf");
    const double alpha0 = q[ib];
    const double target = isnan(def->target_angle) ? alpha0 + def->delta_angle : def->target_angle;
    /* both ends in (0, π), hence every step between them */
    if (!(target > 0 && target < CS_PI) || !(alpha0 > 0 && alpha0 < CS_PI))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: average angle must stay in (0, 180) deg: start %g deg, "
                            "target %g deg", alpha0 / CS_DEG, target / CS_DEG);
    const bool *fixed = cs_linkage_fixed(lk);
    if (!fixed[ib]) return cs_error_set(err, CS_ERR_INVALID, "deploy: the average angle must be fixed in the mask");
    const int K = def->steps;
    if (steps) {
        memset(steps, 0, sizeof *steps * (size_t)K);
        for (int k = 0; k < K; ++k) steps[k].status = CS_NOT_CONVERGED, steps[k].max_von_mises = NAN;
    }
    deploy_run r;
    memset(&r, 0, sizeof r);
    r.lk = lk, r.def = def, r.n = n, r.ib = ib;
    double *work = cs_malloc(sizeof(double) * (size_t)(7 * n + csi_lk_snapshot_size(lk)));
    if (!work) return cs_error_set(err, CS_ERR_NOMEM, "deploy: out of memory");
    double *hint = work;
    r.col = work + n, r.y = work + 2 * n, r.bump = work + 3 * n, r.u = work + 4 * n, r.t = work + 5 * n;
    r.u1 = work + 6 * n, r.snap = work + 7 * n;
    cs_model model = cs_linkage_model(lk);
    build_bump(lk, q, fixed, r.bump);
    r.amp = def->perturbation * (def->perturbation_relative ? joint_box_diagonal(lk, q) : 1.0);
    r.bumped = r.amp == 0;
    /* Saddles are left along the bump's side (up or down); without a bump the solver stays on
     * the symmetric branch and reports its instability instead of picking a side at random. */
    for (int64_t i = 0; i < n; ++i) hint[i] = r.amp * r.bump[i];
    cs_newton_def nd0 = def->newton;
    nd0.negative_curvature = def->newton.negative_curvature && r.amp != 0;
    nd0.escape_hint = r.amp != 0 ? hint : NULL;
    r.solver = cs_newton_create(&model, fixed, &nd0, err);
    if (!r.solver) {
        cs_free(work);
        return err ? err->status : CS_ERR_INVALID;
    }
    r.stable = true;
    /* The first step's tangent needs a factorization at the start point. */
    if (def->predictor) {
        st = cs_newton_solve(r.solver, q, &r.rep, err);
        if (st != CS_OK) {
            char msg[CS_ERROR_MSG_LEN];
            snprintf(msg, sizeof msg, "%s", err ? err->message : "");
            cs_error_set(err, st, "deploy: equilibrium at the start angle %.6g deg: %s", alpha0 / CS_DEG, msg);
            goto done;
        }
        r.have_solve = true, r.stable = r.rep.stable;
    }
    const double delta = (target - alpha0) / K;
    for (int k = 0; k < K; ++k) {
        cs_deploy_step rec;
        memset(&rec, 0, sizeof rec);
        double t0 = cs_clock_seconds();
        const double abar = k == K - 1 ? target : alpha0 + (k + 1) * delta;
        st = step_to(&r, q, abar, &rec, err);
        if (st == CS_OK && k == K - 1) st = polish(&r, q, &rec, err);
        rec.stable = r.stable;
        rec.status = st;
        if (st == CS_OK) {
            cs_status rs = record_state(lk, q, def, &rec, err);
            if (rs != CS_OK) st = rec.status = rs;
        } else {
            rec.alpha_bar = abar;
        }
        rec.seconds = cs_clock_seconds() - t0;
        if (steps) steps[k] = rec;
        if (st != CS_OK) {
            /* q and the linkage are at the last converged state (step_to restores them) */
            char msg[CS_ERROR_MSG_LEN];
            snprintf(msg, sizeof msg, "%s", err ? err->message : "");
            cs_error_set(err, st, "deploy: step %d/%d (average angle %.6g deg) failed: %s", k + 1, K, abar / CS_DEG, msg);
            goto done;
        }
        if (def->progress && !def->progress(def->progress_ctx, k, K, &rec)) {
            st = cs_error_set(err, CS_NOT_CONVERGED, "deploy: stopped by callback after step %d/%d", k + 1, K);
            goto done;
        }
    }
    if (!r.stable)
        st = cs_error_set(err, CS_NOT_POSDEF, "deploy: the final state (average angle %.6g deg) is not stable",
                          target / CS_DEG);
done:
    cs_newton_destroy(&r.solver);
    cs_free(work);
    return st;
}
