/* Deployment by continuation in the average opening angle ᾱ (thesis §2.2, §3.4, Appendix A.1;
 * docs/equations.md "Deployment"; see include/cshell/deploy.h for the algorithm), or in the
 * cables' shortening s (thesis §6.1; cshell/linkage_cables.h): the same steps, with the parameter
 * read, set and differentiated through param, set_param, param_force and the mixed column. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/linkage_cables.h"
#include "cshell/linkage_modes.h"
#include "geom/vec3.h"
#include "linkage/linkage_internal.h"

cs_deploy_def cs_deploy_def_default(void)
{
    cs_deploy_def d;
    memset(&d, 0, sizeof d);
    d.target_angle = NAN;
    d.delta_angle = 0.0;
    d.steps = 40;
    d.stepping = CS_DEPLOY_STEP_FIXED; /* adaptive steps: fewer iterations on some inputs, more on others (README) */
    d.outputs = CS_DEPLOY_OUTPUT_INTERPOLATED;
    d.limit_tol = 0.05;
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
    /* ... and damps the shift of a failed full step there rather than backtracking (newton.h
     * max_dampings; measured on nonuniform_linkage.obj --up: 322 -> 233 Newton iterations) */
    d.newton.max_dampings = 8;
    d.final_gtol_rel = 1e-12;
    d.final_gtol_abs = 1e-13;
    d.perturbation = 0.0;
    d.branching = CS_DEPLOY_BRANCH_EIGEN;
    /* Three steps: on lattice_rbf.json the two sides of its symmetric bifurcation differ by round-
     * off (mirror images), on nonuniform_linkage.obj's (stacked rods: not mirror symmetric) by
     * 1e-10 of the energy after three steps; genuinely different branches differ by percents. */
    d.branch_steps = 3;
    d.branch_tie = 1e-8;
    d.eigen = cs_eigen_def_default();
    d.start_report = NULL;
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
    if (def->stepping != CS_DEPLOY_STEP_ADAPTIVE && def->stepping != CS_DEPLOY_STEP_FIXED)
        return cs_error_set(err, CS_ERR_INVALID, "deploy: unknown stepping %d", (int)def->stepping);
    if (def->outputs != CS_DEPLOY_OUTPUT_EXACT && def->outputs != CS_DEPLOY_OUTPUT_INTERPOLATED)
        return cs_error_set(err, CS_ERR_INVALID, "deploy: unknown outputs %d", (int)def->outputs);
    if (!(isfinite(def->limit_tol) && def->limit_tol > 0))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: limit_tol must be finite and > 0 (got %g)", def->limit_tol);
    if (!isnan(def->target_angle) && !isfinite(def->target_angle))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: target_angle must be finite or NAN");
    if (!isfinite(def->delta_angle)) return cs_error_set(err, CS_ERR_INVALID, "deploy: delta_angle must be finite");
    if (!(def->curvature_weight >= 0 && def->curvature_weight <= 1))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: curvature_weight must be in [0, 1] (got %g)",
                            def->curvature_weight);
    if (!isfinite(def->perturbation)) return cs_error_set(err, CS_ERR_INVALID, "deploy: perturbation must be finite");
    if (def->branching != CS_DEPLOY_BRANCH_EIGEN && def->branching != CS_DEPLOY_BRANCH_BUMP)
        return cs_error_set(err, CS_ERR_INVALID, "deploy: unknown branching %d", (int)def->branching);
    if (def->branch_steps < 1) return cs_error_set(err, CS_ERR_INVALID, "deploy: branch_steps must be >= 1 (got %d)",
                                                   def->branch_steps);
    if (!(isfinite(def->branch_tie) && def->branch_tie >= 0))
        return cs_error_set(err, CS_ERR_INVALID, "deploy: branch_tie must be finite and >= 0");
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
cs_deploy_step cs_deploy_step_none(void)
{
    cs_deploy_step s;
    memset(&s, 0, sizeof s);
    s.status = CS_NOT_CONVERGED;
    s.max_von_mises = s.critical_eigenvalue = s.other_energy = s.lowest_eigenvalue = s.fold_angle = NAN;
    return s;
}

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

/* The path state of a deployment: what the next step's prediction and tolerances depend on (copied
 * when a branch switch tries both sides). */
typedef struct path_state {
    bool have_solve;     /* the solver's last factorization is at the converged state */
    bool stable;         /* ... and that state is stable */
    bool bumped;         /* a step with the initial bump has converged (always true with eigen branching) */
    double g0;           /* first gradient norm of the last corrector */
    double scale;        /* h |∂g_f/∂ᾱ| of the step (0 = unknown): its corrector's tolerance scale */
    int last_iterations; /* Newton iterations of the last step's corrector */
    double a0, e0, tau0; /* ᾱ, energy and torque of the last state checked for a jump (limit point) */
    double lam_a, lam;   /* ᾱ and lowest-eigenvalue estimate of the last stable state (NAN: none) */
    double fold;         /* the fold angle those estimates predict ahead (NAN: none; header note "Fold test") */
} path_state;

/* State of one deployment, shared by its steps. */
typedef struct deploy_run {
    cs_linkage *lk;
    const cs_deploy_def *def;
    cs_newton *solver;
    int64_t n, ib;
    bool cables;            /* the parameter is the cables' shortening s (else ᾱ = q[ib]) */
    int K;
    double alpha0, delta, target;
    double *col, *y, *bump; /* n each: mixed column, tangent solve, unit bump */
    double *u, *t, *u1;     /* n each: predicted step, its curvature, the first-order step */
    double *hint;           /* n: the side a saddle is left on (Newton's escape hint) */
    double *snap;           /* the last converged state (csi_lk_snapshot_save) */
    double amp;             /* bump amplitude (m; bump branching only) */
    double diag;            /* the joints' xy bounding-box diagonal (m) */
    path_state ps;
    bool watch;             /* eigen branching: correctors stop at an indefinite Hessian (critical point) */
    bool critical;          /* the last step_to stopped at a critical point (q there) */
    cs_linkage_modes *modes; /* eigen branching: lowest eigenpair of the reduced Hessian */
    double *v, *qc, *qt;    /* n each: critical mode, critical point, trial point */
    double push;            /* the amplitude of the push along ±v (branch_amplitude) */
    double *jd;             /* njoints: scratch of up_score */
    double *qk;             /* n: the first side's state after the critical step */
    double *csnap, *psnap;  /* snapshots of the critical point and of the state before the current step
                               (eigen branching only) */
    double *side_snap[2], *side_q[2]; /* each side's final state */
    cs_deploy_step *side_rec[2];       /* each side's records (branch_steps each) */
    cs_deploy_step *out;               /* the kept side's records */
    double *step_snap[2];              /* each side's state after each of its steps (snapshot, then q) */
    int kept;                          /* the side kept by the last branch switch */
    bool adaptive;                     /* adaptive stepping (header note "Stepping") */
    double h;                          /* ... the current solver step length (signed like delta) */
    double h_min;                      /* ... its smallest length */
    double h_crit;                     /* ... the length to which a critical point is located */
    int iter_cap;                      /* > 0: the corrector's iteration budget of a step that can still halve */
    double stiffness_volume;           /* Y V0 of the linkage (J): the energy scale of round-off */
    double *qp;                        /* n: adaptive stepping: the last step's predicted state */
    double *mass, *ev, *ey;            /* n each: unit-density lumped mass, lowest-mode estimate, scratch */
    bool have_ev;                      /* ev holds an estimate (else it is seeded) */
    bool predicted;                    /* ... whether that step made a prediction */
    bool interp;                       /* solver steps pass output angles, interpolated there (header note
                                          "Outputs"; off within a branch switch's steps) */
    bool iv_valid;                     /* ... the last solver step passed an output angle: the interval */
    double iv_a0, iv_a1;               /* ... its ends' angles */
    double *iv_snap0, *iv_snap1;       /* ... snapshots of its ends (the start's chart, the current state) */
    double *iv_t0, *iv_q1, *iv_t1;     /* n each: the start's tangent, the end and its tangent in that chart */
    bool at_interp;                    /* q and the linkage are at an interpolated state (not iv_snap1) */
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

/* The continuation parameter at the state q: ᾱ, or the cables' shortening (held by the linkage). */
static double param(const deploy_run *r, const double *q)
{
    return r->cables ? cs_linkage_cable_shortening(r->lk) : q[r->ib];
}

/* Set the parameter (q[ib], or the linkage's shortening: in [0, 1), checked at the start). */
static void set_param(deploy_run *r, double *q, double v)
{
    if (r->cables) cs_linkage_set_cable_shortening(r->lk, v, NULL);
    else q[r->ib] = v;
}

/* ∂E/∂t of the parameter t at the converged state q, g its gradient: the torque τ = g[ib], or ∂E/∂s. */
static double param_force(const deploy_run *r, const double *q, const double *g)
{
    return r->cables ? cs_linkage_cable_shortening_force(r->lk, q) : g[r->ib];
}

/* The parameter of step k (the last one exactly the target). */
static double step_angle(const deploy_run *r, int k)
{
    return k == r->K - 1 ? r->target : r->alpha0 + (k + 1) * r->delta;
}

/* Whether the correctors that follow stop at critical points (watch; eigen branching only); the
 * solver's other options, its stopping rules of the moment included, stay. */
static cs_status set_watch(deploy_run *r, bool watch, cs_error *err)
{
    r->watch = watch && r->def->branching == CS_DEPLOY_BRANCH_EIGEN;
    cs_newton_def d = cs_newton_get_def(r->solver);
    d.stop_on_indefinite = r->watch;
    return cs_newton_set_def(r->solver, &d, err);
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

/* r->y ← −∂x* / ∂t at the converged, stable state q (t = ᾱ or s): H_ff⁻¹ ∂²E/∂x_f∂t by the
 * solver's unshifted factorization there, the mixed column into r->col (implicit function theorem
 * on ∇_f E(x*(t), t) = 0). False when the back-solve fails. */
static bool path_tangent(deploy_run *r, double *q)
{
    if (r->cables) cs_linkage_cable_mixed(r->lk, q, r->col); /* ∂²E/∂x∂s: s is not in q */
    else mixed_column(cs_newton_hessian(r->solver), r->ib, r->col);
    return cs_newton_solve_last(r->solver, r->col, r->y, NULL) == CS_OK;
}

/* q ← the converged state advanced to ᾱ = abar along the tangent ∂x* / ∂ᾱ = −H_ff⁻¹ ∂²E/∂x_f∂ᾱ
 * (implicit function theorem; the solve reuses the converged state's unshifted factorization),
 * plus the path's curvature term (def->curvature_weight > 0, after the bumped first step, and not
 * after a step whose corrector needed at most one iteration: the tangent is enough there and the
 * term costs about one); r->u1 keeps the first-order step. Sets r->ps.scale = |h| |∂²E/∂x_f∂ᾱ|, the
 * gradient the step would cause if x stayed. Returns whether a prediction was made (not after
 * an unstable state: no such factorization); *st gets an error of the curvature term (q then
 * unchanged). */
static bool predict(deploy_run *r, double *q, double abar, cs_status *st, cs_error *err)
{
    bool ok = false;
    double h = abar - param(r, q);
    r->ps.scale = 0.0;
    if (r->def->predictor && r->ps.have_solve && r->ps.stable) {
        ok = path_tangent(r, q);
        r->ps.scale = r->cables ? 0.0 : fabs(h) * free_norm(r, r->col); /* cables: below */
    }
    if (ok) {
        for (int64_t i = 0; i < r->n; ++i) r->u[i] = -h * r->y[i];
        if (!r->cables) r->u[r->ib] = h;
        memcpy(r->u1, r->u, sizeof(double) * (size_t)r->n);
        /* the curvature term differentiates along (∂x* / ∂t, 1) in q: with the cables' shortening,
         * which is not in q, it would miss the parameter's own terms (first order only) */
        if (!r->cables && r->def->curvature_weight > 0 && r->ps.bumped && r->ps.last_iterations > 1 &&
            (*st = add_curvature(r, q, err)) != CS_OK)
            return false;
        for (int64_t i = 0; i < r->n; ++i) q[i] += r->u[i];
    }
    set_param(r, q, abar);
    if (ok && r->cables) {
        /* A stiff cable on a soft structure: the force the step would cause if x stayed (EA Δs)
         * exceeds the tensions the structure lets the cables take by orders of magnitude (the polar
         * net of tests/test_cables.c: 3e3 times), and a tolerance relative to it stops the corrector
         * on a slack cable. The cables' forces at the predicted state are the step's scale instead. */
        memset(r->t, 0, sizeof(double) * (size_t)r->n);
        csi_lk_cables_q(r->lk, q, r->t, NULL);
        r->ps.scale = free_norm(r, r->t);
    }
    return ok;
}

/* The corrector's stopping rule: relative to the step's scale when known and wanted (the first
 * gradient would reward a poor prediction with a loose tolerance), else to its first gradient. */
static cs_status set_tolerance(deploy_run *r, bool use_scale, cs_error *err)
{
    const cs_newton_def *nd = &r->def->newton;
    int max_iter = r->iter_cap > 0 && r->iter_cap < nd->max_iter ? r->iter_cap : nd->max_iter;
    if (use_scale && r->ps.scale > 0)
        return cs_newton_set_stopping(r->solver, max_iter, 0.0, fmax(nd->gtol_abs, nd->gtol_rel * r->ps.scale), err);
    return cs_newton_set_stopping(r->solver, max_iter, nd->gtol_rel, nd->gtol_abs, err);
}

/* q ← the converged state (restored exactly, frames included), moved by step when not NULL, at
 * ᾱ = abar. */
static void restart(deploy_run *r, double *q, const double *step, double abar)
{
    csi_lk_snapshot_restore(r->lk, r->snap, q);
    if (step)
        for (int64_t i = 0; i < r->n; ++i) q[i] += step[i];
    set_param(r, q, abar);
}

/* One step from the converged state q to ᾱ = abar: predict, correct (from the unpredicted state
 * when the prediction leads nowhere; with bump branching, from the first-order prediction with the
 * first-gradient tolerance when it ends on a saddle), leave a remaining saddle along the bump. With
 * eigen branching a corrector that meets an indefinite Hessian, or ends on a saddle, stops there:
 * r->critical is set and q is that critical point (the caller switches branches). On failure q and
 * the linkage's frames are back at the converged state, exactly. */
static cs_status step_to(deploy_run *r, double *q, double abar, cs_deploy_step *rec, cs_error *err)
{
    csi_lk_snapshot_save(r->lk, r->snap);
    r->critical = false;
    cs_status st = CS_OK;
    bool predicted = predict(r, q, abar, &st, err);
    if (st != CS_OK) return st;
    r->predicted = predicted;
    if (predicted && r->adaptive) memcpy(r->qp, q, sizeof(double) * (size_t)r->n);
    if (!r->ps.bumped) add_bump(r, q);
    st = set_tolerance(r, true, err);
    if (st != CS_OK) return st;
    st = correct(r->solver, q, &r->rep, rec, err);
    if (st != CS_OK && predicted && !r->rep.indefinite_stop) {
        /* the prediction left the basin (or the domain): correct from the converged state instead */
        restart(r, q, NULL, abar);
        if (!r->ps.bumped) add_bump(r, q);
        st = correct(r->solver, q, &r->rep, rec, err);
    }
    if (r->watch && (r->rep.indefinite_stop || (st == CS_OK && !r->rep.stable))) {
        /* a critical point: the caller analyses it (q is there, the solver holds its Hessian) */
        r->critical = true;
        return CS_OK;
    }
    if (st == CS_OK && !r->rep.stable && predicted && r->ps.bumped && r->def->branching == CS_DEPLOY_BRANCH_BUMP) {
        /* A saddle where a branch has just lost stability: the curvature term follows that branch
         * faithfully, and the step's tolerance scale can stop Newton on it before its negative-
         * curvature steps leave it. Redo the step from the first-order prediction with the
         * tolerance relative to the first gradient, as Newton then finds the stable state (the
         * lattice_rbf example's second step). */
        restart(r, q, r->u1, abar);
        st = set_tolerance(r, false, err);
        if (st == CS_OK) st = correct(r->solver, q, &r->rep, rec, err);
    }
    r->ps.g0 = r->rep.grad_norm0;
    r->ps.last_iterations = rec->iterations;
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
    r->ps.have_solve = true, r->ps.stable = r->rep.stable, r->ps.bumped = true;
    return CS_OK;
}

/* The last step's polish: tighter tolerance relative to the step's scale (else to the first
 * gradient of its corrector, whose result already meets its own tolerance), with a bounded
 * budget. */
static cs_status polish(deploy_run *r, double *q, cs_deploy_step *rec, cs_error *err)
{
    const cs_deploy_def *def = r->def;
    int budget = def->newton.max_iter < 50 ? def->newton.max_iter : 50;
    double tol = fmax(def->final_gtol_abs, def->final_gtol_rel * (r->ps.scale > 0 ? r->ps.scale : r->ps.g0));
    cs_status st = cs_newton_set_stopping(r->solver, budget, 0.0, tol, err);
    bool watch = r->watch;
    if (st == CS_OK) st = set_watch(r, false, err); /* a converged stable state: nothing critical ahead */
    if (st != CS_OK) return st;
    st = correct(r->solver, q, &r->rep, rec, err);
    r->ps.stable = r->rep.stable;
    /* A line search that can no longer decrease the energy, or a spent polishing budget, means the
     * tight tolerance is below what round-off allows, not a failure (these iterations only ever
     * lowered the energy). */
    if (st == CS_STALLED || st == CS_NOT_CONVERGED) {
        st = CS_OK;
        cs_error_clear(err);
    }
    cs_status ws = set_watch(r, watch, err);
    return st != CS_OK ? st : ws;
}

/* The smallest energy release counted as a jump, relative to the energy: the trapezoid rule's
 * error on smooth steps stays below it (make bench's scenes and the examples: at most 7e-5 of the
 * energy with 40 fixed steps), and a branch switch at a pitchfork located within a small step,
 * which also lowers the energy below the rule's (by the square of the distance past the
 * bifurcation), releases far less. A second floor, 1e-12 Y V0 (the linkage's stiffness times its
 * volume), is round-off where the energy vanishes (a pantograph). */
#define LIMIT_ENERGY_FLOOR 1e-3

/* The energy released by the move from the last checked state (r->ps.a0, e0, tau0) to a converged
 * state at ᾱ = a with energy e and torque tau (header note "Limit points"): W − ΔE, W = ½ (τ0 + τ)
 * (ᾱ − ᾱ0) the actuation's work by the trapezoid rule, when it exceeds def->limit_tol |W| plus a
 * round-off floor of 1e-9 |E|; else 0. */
static double jump_release(const deploy_run *r, double a, double e, double tau, bool *above_floor)
{
    double w = 0.5 * (r->ps.tau0 + tau) * (a - r->ps.a0), rel = w - (e - r->ps.e0);
    double floor = fmax(LIMIT_ENERGY_FLOOR * fmax(fabs(e), fabs(r->ps.e0)), 1e-12 * r->stiffness_volume);
    if (above_floor) *above_floor = rel > floor;
    return rel > r->def->limit_tol * fabs(w) && rel > floor ? rel : 0.0;
}

/* The state at ᾱ = a (energy e, torque tau) becomes the one later moves are checked from; a jump
 * to it is recorded in rec. */
static void check_jump(deploy_run *r, double a, double e, double tau, cs_deploy_step *rec)
{
    double rel = jump_release(r, a, e, tau, NULL);
    if (rel > 0) rec->limit_point = true, rec->energy_released += rel;
    r->ps.a0 = a, r->ps.e0 = e, r->ps.tau0 = tau;
}

/* The end of step k from its converged state q: the polish of the last step, the record, the jump
 * check of what the adaptive steps have not checked yet (fixed stepping: the whole step). */
static cs_status finish_step(deploy_run *r, double *q, int k, cs_status st, cs_deploy_step *rec, cs_error *err)
{
    if (st == CS_OK && k == r->K - 1) st = polish(r, q, rec, err);
    rec->stable = r->ps.stable;
    rec->status = st;
    if (st == CS_OK) {
        cs_status rs = record_state(r->lk, q, r->def, rec, err);
        if (r->ps.lam_a == param(r, q)) /* with cables the fold would be a shortening: not an angle */
            rec->lowest_eigenvalue = r->ps.lam, rec->fold_angle = r->cables ? NAN : r->ps.fold;
        if (rs != CS_OK) st = rec->status = rs;
        else if (param(r, q) != r->ps.a0)
            check_jump(r, param(r, q), rec->energy, r->cables ? param_force(r, q, NULL) : rec->torque, rec);
    } else if (r->cables) {
        rec->alpha_bar = q[r->ib]; /* the last converged state's */
    } else {
        rec->alpha_bar = step_angle(r, k);
    }
    return st;
}

/* Halvings of a step that meets a critical point (eigen branching): it is located to 1/16 of the
 * step. On lattice_rbf.json (6 steps of 2.5 deg) the critical point met at the end of the second
 * step is far past the path's loss of stability (lowest eigenvalue -1107, unit-mass metric), and its
 * mode leads to a branch 1.3% above the bump's; located to 0.16 deg (lowest eigenvalue -5.8), the
 * branch is the bump's. */
enum { CRITICAL_HALVINGS = 4 };

/* The solver's factorization back at the converged state q (after a stop elsewhere). */
static cs_status refactor(deploy_run *r, double *q, cs_deploy_step *rec, cs_error *err)
{
    cs_newton_report rp;
    cs_status st = cs_newton_factor_at(r->solver, q, &rp, err);
    rec->factorizations += rp.factorizations;
    rec->seconds_factor += rp.seconds_factor;
    rec->seconds_assembly += rp.seconds_assembly;
    return st;
}

/* Adaptive stepping (header note "Stepping"): growth after a corrector of at most GROW_ITERATIONS
 * iterations, the corrector's budget while the step can still halve, and the smallest step as a
 * fraction of the first. Measured on nonuniform_linkage.obj (make bench, 40 output states): also
 * halving after a corrector of more than 10 iterations, with a budget of 30, took 372 iterations (the
 * flat state's buckling and its branch switch cost many whatever the step); without that rule and
 * with 60, 236 (fixed stepping: 329). Growth after at most 4 rather than 3 iterations: bench
 * iterations 276 -> 226 on AsymmOverhanging, 220 -> 219 and 415 -> 413 on nonuniform and the 12 x 12
 * C-shell (smooth steps there take 3-4 iterations at any length up to the path's limit). */
/* A step that released more energy than the floor below and whose state lies farther than this from
 * its prediction (relative to the predicted move; prediction_miss) is retried shorter: a long step
 * over a fold, whose release is small against the work of the whole step. */
#define MISS_RATIO 0.25
/* Interpolated outputs: the largest prediction miss (prediction_miss) of a step whose interval is
 * interpolated. Along smooth paths the second-order prediction misses by 0.2–1.6 % of the move
 * (nonuniform_linkage.obj, steps up to 4 deg); near a fold, where the path turns like √(ᾱ_f − ᾱ)
 * and a cubic does not follow it, by more: lattice_rbf.json deployed back over its fold from 75 to 87
 * deg in 4 outputs, the step over 84 deg missed by 26 % (and interpolated that state 1.8 % off in
 * energy); the 78 deg state, interpolated in a step that missed by 3.7 %, is 1.6e-5 off. */
#define INTERP_MISS 0.05
enum { GROW_ITERATIONS = 4, CAPPED_ITERATIONS = 60, ADAPTIVE_HALVINGS = 6,
       ADAPTIVE_FIRST_FRACTION = 6 /* the first step: at most 1/6 of the deployment */ };

/* How far the converged state q of the last step lies from its prediction, relative to the
 * predicted move (joint positions, max norm); 0 without a prediction. Along a smooth path the
 * second-order prediction errs by a small fraction of the move; after a jump to another branch, by
 * more than the move. */
static double prediction_miss(const deploy_run *r, const double *q)
{
    if (!r->predicted) return 0.0;
    double miss = 0.0, move = 0.0;
    for (int64_t j = 0; j < cs_linkage_njoints(r->lk); ++j)
        for (int c = 0; c < 3; ++c) {
            int64_t i = cs_linkage_joint_var(r->lk, j) + CS_LINKAGE_P + c;
            miss = fmax(miss, fabs(q[i] - r->qp[i])), move = fmax(move, fabs(r->u[i]));
        }
    return move > 0 ? miss / move : 0.0;
}

/* The next adaptive step's angle from lo towards abar: h clamped to the rest (a rest below a
 * quarter of h more is taken with it, no sliver step). */
static double next_angle(const deploy_run *r, double lo, double abar)
{
    double rest = abar - lo;
    if (fabs(rest) <= 1.25 * fabs(r->h)) return abar;
    double a = lo + copysign(fabs(r->h), rest);
    return fabs(abar - a) <= 1e-12 * fabs(r->delta) ? abar : a;
}

/* Fold test (header note): inverse-iteration back-solves per estimate, and the relative change of
 * the estimate that ends them. Warm-started from the last step's vector, 2–3 back-solves reach the
 * tolerance where one mode is well below the others (near a fold); elsewhere the estimate is an
 * upper bound of the lowest eigenvalue (a Rayleigh quotient), and an imprecise one does no harm:
 * only falling estimates close to zero predict a fold. */
enum { FOLD_ITERATIONS = 8, FOLD_LOOKAHEAD = 3 /* output steps */ };
#define FOLD_RTOL 1e-4

/* The lowest eigenvalue of H_ff v = λ M v at the converged, stable state q by inverse iteration with
 * the solver's factorization there (r->ev: the vector, M-normalised). */
static cs_status lowest_estimate(deploy_run *r, double *lambda, cs_error *err)
{
    const bool *fixed = cs_linkage_fixed(r->lk);
    cs_status st = cs_linkage_lumped_mass(r->lk, true, r->mass, err);
    if (st != CS_OK) return st;
    if (!r->have_ev) { /* a fixed, deterministic start with components along every mode */
        uint64_t s = 0x9E3779B97F4A7C15ull;
        for (int64_t i = 0; i < r->n; ++i) {
            s ^= s << 13, s ^= s >> 7, s ^= s << 17;
            r->ev[i] = fixed[i] ? 0.0 : (double)(s >> 11) / 9007199254740992.0 - 0.5;
        }
        r->have_ev = true;
    }
    double lam = NAN;
    for (int it = 0; it < FOLD_ITERATIONS; ++it) {
        for (int64_t i = 0; i < r->n; ++i) r->ey[i] = fixed[i] ? 0.0 : r->mass[i] * r->ev[i];
        if ((st = cs_newton_solve_last(r->solver, r->ey, r->y, err)) != CS_OK) return st;
        double ymv = 0.0, ymy = 0.0;
        for (int64_t i = 0; i < r->n; ++i)
            if (!fixed[i]) ymv += r->y[i] * r->ey[i], ymy += r->y[i] * r->mass[i] * r->y[i];
        if (!(ymy > 0) || !isfinite(ymy)) break;
        double next = ymv / ymy, scale = 1.0 / sqrt(ymy);
        for (int64_t i = 0; i < r->n; ++i) r->ev[i] = r->y[i] * scale;
        bool done = fabs(next - lam) <= FOLD_RTOL * fabs(next);
        lam = next;
        if (done) break;
    }
    *lambda = lam;
    return CS_OK;
}

/* After an accepted solver step to ᾱ = a: the lowest-eigenvalue estimate there (stable states) and
 * the fold it predicts (header note "Fold test"). */
static cs_status fold_monitor(deploy_run *r, double a, cs_error *err)
{
    double lam = NAN;
    r->ps.fold = NAN;
    if (r->ps.have_solve && r->ps.stable) {
        cs_status st = lowest_estimate(r, &lam, err);
        if (st != CS_OK) return st;
    }
    if (isfinite(lam) && lam > 0 && isfinite(r->ps.lam) && lam < r->ps.lam && a != r->ps.lam_a) {
        double af = a + lam * lam * (a - r->ps.lam_a) / (r->ps.lam * r->ps.lam - lam * lam);
        if ((af - a) * r->delta > 0 && fabs(af - a) <= FOLD_LOOKAHEAD * fabs(r->delta)) r->ps.fold = af;
    }
    r->ps.lam = lam, r->ps.lam_a = a;
    return CS_OK;
}

/* The interval of an accepted solver step from the state in r->snap (ᾱ = a0, its first-order step
 * r->u1 = h ∂x* / ∂ᾱ) to the current state q (ᾱ = a1, its tangent in r->t) that passed output angles:
 * both ends and both tangents in the chart of the start (header note "Outputs"). */
static void open_interval(deploy_run *r, const double *q, double a0, double a1)
{
    double h = a1 - a0;
    for (int64_t i = 0; i < r->n; ++i) r->iv_t0[i] = r->u1[i] / h;
    r->iv_t0[r->ib] = 1.0, r->t[r->ib] = 1.0;
    csi_lk_chart_rebase(r->lk, r->snap, q, r->t, r->iv_q1, r->iv_t1);
    memcpy(r->iv_snap0, r->snap, sizeof(double) * (size_t)csi_lk_snapshot_size(r->lk));
    csi_lk_snapshot_save(r->lk, r->iv_snap1);
    r->iv_a0 = a0, r->iv_a1 = a1, r->iv_valid = true;
}

/* q and the linkage ← the cubic Hermite interpolation in ᾱ of the interval at ᾱ = a, in its
 * start's chart, accepted (ω folded, frames transported: a state like a solved one). */
static cs_status interpolate(deploy_run *r, double *q, double a, cs_error *err)
{
    const bool *fixed = cs_linkage_fixed(r->lk);
    double h = r->iv_a1 - r->iv_a0, s = (a - r->iv_a0) / h, s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = (s3 - 2 * s2 + s) * h, h01 = 3 * s2 - 2 * s3, h11 = (s3 - s2) * h;
    csi_lk_snapshot_restore(r->lk, r->iv_snap0, q);
    for (int64_t i = 0; i < r->n; ++i)
        if (!fixed[i]) q[i] = h00 * q[i] + h10 * r->iv_t0[i] + h01 * r->iv_q1[i] + h11 * r->iv_t1[i];
    q[r->ib] = a;
    r->at_interp = true;
    return cs_linkage_set_state(r->lk, q, err);
}

/* Output k inside the interval: its interpolated state and record (no solver work of its own). */
static cs_status output_interpolated(deploy_run *r, double *q, int k, cs_deploy_step *rec, cs_error *err)
{
    cs_status st = interpolate(r, q, step_angle(r, k), err);
    if (st == CS_OK) st = record_state(r->lk, q, r->def, rec, err);
    rec->alpha_bar = step_angle(r, k);
    rec->interpolated = true, rec->stable = r->ps.stable, rec->status = st;
    return st;
}

/* From the converged state q to ᾱ = abar in solver steps. A step that stops at a critical point
 * from a stable state is retried at half the length, from that state, down to 1/2^CRITICAL_HALVINGS
 * of the output step (adaptive: down to r->h_crit), then reported (r->critical, q at the critical
 * point, r->snap the state it started from); a step that converges moves the start on, and the next
 * one aims at abar again. A critical stop that comes from an unstable state, or without stops, is
 * not halved. Adaptive stepping also retries at half the length a step whose corrector failed within
 * its capped budget or that jumped, while it is longer than r->h_min, and sets the next length from
 * the corrector's iterations. */
static cs_status advance(deploy_run *r, double *q, double abar, cs_deploy_step *rec, cs_error *err)
{
    const bool adaptive = r->adaptive;
    const double hmin = adaptive ? r->h_crit : fabs(r->delta) / (double)(1 << CRITICAL_HALVINGS);
    double lo = param(r, q), hf = abar - lo; /* hf: fixed stepping's step */
    bool grow = true;                     /* no growth right after a rejected step */
    bool clamp = false;                   /* interpolated outputs: land on abar (below) */
    r->iv_valid = false;
    if (r->interp && lo == abar) return CS_OK; /* the end of the last interval */
    for (;;) {
        /* interpolated outputs: a step from a stable state aims at the target, past abar (header
         * note "Outputs"); one past abar that cannot be halved further and stops at a critical
         * point, or that jumps, is redone landing on abar: the critical point or the jump is then
         * met after the output angle, whose state stays on the near side of it (the far side's
         * states are solved, from the branch switch or the jump, on) */
        bool free_step = r->interp && !clamp && r->def->predictor && r->ps.have_solve && r->ps.stable;
        double a = adaptive                                          ? next_angle(r, lo, free_step ? r->target : abar)
                   : fabs(abar - (lo + hf)) <= 1e-12 * fabs(r->delta) ? abar
                                                                      : lo + hf;
        if (free_step) { /* a step that ends within round-off of an output angle ends on it */
            int j = (int)lround((a - r->alpha0) / r->delta) - 1;
            if (j >= 0 && j < r->K && fabs(a - step_angle(r, j)) <= 1e-9 * fabs(r->delta)) a = step_angle(r, j);
        }
        double h = adaptive ? a - lo : hf;
        bool passes = free_step && (a - abar) * r->delta > 0;
        bool can_halve = adaptive && fabs(h) > r->h_min * (1 + 1e-12);
        /* From an unstable state (a saddle a branch switch leaves behind) the corrector's descent to
         * the stable branch is the same walk whatever the step's length: it gets the full budget,
         * and a clear jump (rel > 0 below) is kept as it is. Only a release that the actuation's
         * work over the step (the trapezoid rule) blurs, above the floor but within its tolerance,
         * is resolved by the shortest step, at once (halving repeated the descent up to six times:
         * `cshell deploy nonuniform_linkage.obj --up --stepping adaptive` 300 -> 162 iterations, the
         * 12 x 12 C-shell lattice12_rbf.json 1582 -> 584, bench AsymmOverhanging 417 -> 226). */
        bool from_saddle = !(r->ps.have_solve && r->ps.stable);
        int it0 = rec->iterations;
        r->iter_cap = can_halve && !from_saddle ? CAPPED_ITERATIONS : 0;
        cs_status st = step_to(r, q, a, rec, err);
        r->iter_cap = 0;
        bool reject = false, to_min = false;
        if (st > 0 && can_halve) reject = true; /* step_to restored the converged state */
        else if (st != CS_OK) {
            if (r->psnap) csi_lk_snapshot_restore(r->lk, r->psnap, q); /* the state before the step */
            return st;
        } else if (r->critical) {
            bool located = fabs(h) <= hmin * (1 + 1e-12);
            if (!passes && (!(r->ps.have_solve && r->ps.stable) || located)) return CS_OK;
            csi_lk_snapshot_restore(r->lk, r->snap, q);
            reject = true, clamp = passes && located;
        } else if (adaptive) {
            double tau = param_force(r, q, cs_newton_gradient(r->solver));
            bool released;
            double rel = jump_release(r, a, r->rep.energy, tau, &released);
            /* a step past abar needs the tangent at its end (into r->t: the fold test below
             * overwrites r->y), and is not interpolated across a jump nor where the path bends
             * away from the prediction (near a fold) */
            bool no_interval = passes && (rel > 0 || !r->predicted || prediction_miss(r, q) > INTERP_MISS ||
                                          !path_tangent(r, q));
            if (passes && !no_interval)
                for (int64_t i = 0; i < r->n; ++i) r->t[i] = -r->y[i];
            clamp = clamp || no_interval;
            bool blurred = from_saddle && released && rel == 0;
            if (no_interval ||
                (can_halve && (from_saddle ? blurred : rel > 0 || (released && prediction_miss(r, q) > MISS_RATIO)))) {
                csi_lk_snapshot_restore(r->lk, r->snap, q);
                reject = true;
                to_min = blurred;
            } else {
                check_jump(r, a, r->rep.energy, tau, rec);
                if (rec->iterations - it0 <= GROW_ITERATIONS && grow) r->h *= 2.0;
                grow = true;
            }
        }
        if (reject) {
            if (r->ps.have_solve && r->ps.stable && (st = refactor(r, q, rec, err)) != CS_OK) return st;
            if (adaptive) r->h = copysign(to_min ? r->h_min : fmax(0.5 * fabs(h), r->h_min), h), ++rec->retries, grow = false;
            else hf *= 0.5;
            continue;
        }
        ++rec->substeps;
        if ((st = fold_monitor(r, a, err)) != CS_OK) return st;
        if (a == abar) return CS_OK;
        if (passes) {
            open_interval(r, q, lo, a);
            return CS_OK;
        }
        lo = a, hf = abar - lo;
    }
}

/* Step k from the converged state q into rec (zeroed first); r->critical when it stopped at a
 * critical point (rec then holds the work so far). */
static cs_status run_step(deploy_run *r, double *q, int k, cs_deploy_step *rec, cs_error *err)
{
    *rec = cs_deploy_step_none();
    double t0 = cs_clock_seconds();
    cs_status st;
    if (r->iv_valid && (step_angle(r, k) - r->iv_a1) * r->delta < 0) {
        st = output_interpolated(r, q, k, rec, err); /* inside the last solver step */
    } else {
        if (r->psnap) csi_lk_snapshot_save(r->lk, r->psnap);
        st = advance(r, q, step_angle(r, k), rec, err);
        if (st == CS_OK && r->iv_valid) st = output_interpolated(r, q, k, rec, err);
        else if (!r->critical) st = finish_step(r, q, k, st, rec, err);
    }
    rec->seconds = cs_clock_seconds() - t0;
    return st;
}

/* ---- branch switching at a critical point (eigen branching) ------------------------------- */

/* How much a displacement d (nvars) at the state q moves the layout's interior "up": along the joint
 * normals, relative to its border, as the bump pushes it. The joints' normal displacements
 * d_j = n_j · d_p minus their least-squares plane c0 + c1 x + c2 y (a tilt, e.g. about a pinned
 * joint whose frame is held, is no buckling sense), weighted by the bump's shape (largest inside,
 * zero on the border), summed; when that sum vanishes (an antisymmetric mode), the plain sum of d_j. */
static double up_score(deploy_run *r, const double *q, const double *d)
{
    int64_t nj = cs_linkage_njoints(r->lk);
    double A[3][3] = {{0}}, rhs[3] = {0}, c[3] = {0};
    for (int64_t j = 0; j < nj; ++j) {
        double ta[3], tb[3], nrm[3];
        cs_linkage_joint_frame(r->lk, q, j, ta, tb, nrm);
        int64_t p = cs_linkage_joint_var(r->lk, j) + CS_LINKAGE_P;
        double dn = v3_dot(nrm, d + p), basis[3] = {1.0, q[p], q[p + 1]};
        r->jd[j] = dn;
        for (int a = 0; a < 3; ++a) {
            rhs[a] += basis[a] * dn;
            for (int b = 0; b < 3; ++b) A[a][b] += basis[a] * basis[b];
        }
    }
    /* the 3 x 3 normal equations by Cramer's rule (no plane when the joints are collinear) */
    double det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
                 A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    if (fabs(det) > 1e-12 * fabs(A[0][0] * A[1][1] * A[2][2]))
        for (int k = 0; k < 3; ++k) {
            double M[3][3];
            memcpy(M, A, sizeof M);
            for (int a = 0; a < 3; ++a) M[a][k] = rhs[a];
            c[k] = (M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) - M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                    M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0])) / det;
        }
    double w = 0.0, plain = 0.0, mag = 0.0;
    for (int64_t j = 0; j < nj; ++j) {
        int64_t p = cs_linkage_joint_var(r->lk, j) + CS_LINKAGE_P;
        double res = r->jd[j] - (c[0] + c[1] * q[p] + c[2] * q[p + 1]);
        w += r->bump[p + 2] * res, plain += r->jd[j], mag += fabs(r->jd[j]);
    }
    return fabs(w) > 1e-9 * mag ? w : plain;
}

/* Amplitude of the push along ±v from the critical point r->qc (cs_linkage_branch_amplitude on the
 * layout's size). */
static double branch_amplitude(deploy_run *r, const double *dir)
{
    return cs_linkage_branch_amplitude(r->lk, r->qc, dir, r->diag > 0 ? r->diag : 1.0, r->qt);
}

/* From q near the critical point (at its ᾱ), the rest of step k without stops: correct there, then
 * on to the step's ᾱ, finish it into rec. On failure q and the frames are back at the converged
 * state before step k (r->psnap). */
static cs_status complete_step(deploy_run *r, double *q, int k, cs_deploy_step *rec, cs_error *err)
{
    double t0 = cs_clock_seconds();
    cs_status st = set_watch(r, false, err);
    if (st == CS_OK) st = set_tolerance(r, true, err);
    if (st == CS_OK) st = correct(r->solver, q, &r->rep, rec, err);
    if (st == CS_OK) {
        r->ps.g0 = r->rep.grad_norm0, r->ps.last_iterations = rec->iterations;
        r->ps.have_solve = true, r->ps.stable = r->rep.stable, r->ps.bumped = true;
        if (param(r, q) != step_angle(r, k))
            st = r->adaptive ? advance(r, q, step_angle(r, k), rec, err) : step_to(r, q, step_angle(r, k), rec, err);
    }
    if (st > 0) csi_lk_snapshot_restore(r->lk, r->psnap, q);
    st = finish_step(r, q, k, st, rec, err);
    rec->seconds += cs_clock_seconds() - t0;
    return st;
}

/* One side s (±1) of a branch switch from the critical point (restored, frames included): push
 * along s v by the amplitude of branch_amplitude, correct (negative curvature towards s v), finish
 * step k (its state into after_k when not NULL), then follow m − 1 more steps without stops; records
 * into rec[0 .. m). same (not NULL): the other side's state after step k; when this side reaches it
 * too (joints within 1e-6 of the layout's size, about the correctors' tolerance: an imperfect
 * bifurcation or a fold, whose two sides lead to one branch) it stops there, *merged set. */
/* Keep the state after the j-th step of side i (a stop by the progress callback goes back to it). */
static void keep_step(deploy_run *r, int i, int j, const double *q)
{
    int64_t ns = csi_lk_snapshot_size(r->lk);
    double *slot = r->step_snap[i] + (size_t)j * (size_t)(ns + r->n);
    csi_lk_snapshot_save(r->lk, slot);
    memcpy(slot + ns, q, sizeof(double) * (size_t)r->n);
}

static cs_status follow_side(deploy_run *r, double *q, int k, int m, int i, double s, const cs_deploy_step *pre,
                             const double *same, double *after_k, bool *merged, cs_deploy_step *rec, cs_error *err)
{
    csi_lk_snapshot_restore(r->lk, r->csnap, q);
    for (int64_t i = 0; i < r->n; ++i) r->hint[i] = s * r->v[i];
    cs_linkage_line_point(r->lk, r->qc, r->hint, r->push, q);
    rec[0] = *pre;
    rec[0].branch = s > 0 ? 1 : -1;
    cs_status st = complete_step(r, q, k, &rec[0], err);
    *merged = false;
    if (st == CS_OK) keep_step(r, i, 0, q);
    if (st == CS_OK && after_k) memcpy(after_k, q, sizeof(double) * (size_t)r->n);
    if (st == CS_OK && same) {
        double dev = 0.0;
        for (int64_t j = 0; j < cs_linkage_njoints(r->lk); ++j)
            for (int c = 0; c < 3; ++c) {
                int64_t i = cs_linkage_joint_var(r->lk, j) + CS_LINKAGE_P + c;
                dev = fmax(dev, fabs(q[i] - same[i]));
            }
        if ((*merged = dev <= 1e-6 * r->diag)) return st;
    }
    for (int j = 1; j < m && st == CS_OK; ++j)
        if ((st = run_step(r, q, k + j, &rec[j], err)) == CS_OK) keep_step(r, i, j, q);
    return st;
}

/* At the critical point q of step k (rec: the work so far): the lowest eigenpair (λ, v) of the
 * reduced Hessian there (unit-mass metric); with λ < 0, the step goes on along ±v: the forced side
 * (def->perturbation's sign, v oriented up), or both sides for branch_steps steps, keeping the lower
 * energy at the last of them (a relative difference below branch_tie keeps up). Records steps k ..
 * k + *done − 1 into out; q and the solver end at the kept state. Without a negative eigenvalue (a
 * failed factorization of a numerically singular Hessian) the step is corrected on as usual. */
static cs_status branch_switch(deploy_run *r, double *q, int k, cs_deploy_step *rec, cs_deploy_step *out, int *done,
                               cs_error *err)
{
    cs_status st = CS_OK;
    *done = 1;
    double lam = NAN;
    if (!r->modes) {
        cs_linkage_modes_def md = cs_linkage_modes_def_default();
        md.eigen = r->def->eigen;
        if (!(r->modes = cs_linkage_modes_create(r->lk, &md, err))) return err->status;
    }
    cs_error e;
    cs_eigen_report er;
    cs_status es = cs_linkage_modes_lowest(r->modes, r->lk, cs_newton_hessian(r->solver), 1, &lam, r->v, &er, &e);
    if (es == CS_ERR_NOMEM) return cs_error_set(err, es, "deploy: %s", e.message);
    double t0 = cs_clock_seconds();
    if (es != CS_OK || !(lam < 0)) {
        /* nothing to switch to: finish the step without stopping (Newton's own shifted steps) */
        st = complete_step(r, q, k, rec, err);
        rec->seconds += cs_clock_seconds() - t0;
        out[0] = *rec;
        cs_status ws = set_watch(r, true, err);
        return st != CS_OK ? st : ws;
    }
    if (up_score(r, q, r->v) < 0) /* orient the mode up */
        for (int64_t i = 0; i < r->n; ++i) r->v[i] = -r->v[i];
    rec->critical_eigenvalue = lam;
    memcpy(r->qc, q, sizeof(double) * (size_t)r->n);
    csi_lk_snapshot_save(r->lk, r->csnap);
    r->push = branch_amplitude(r, r->v);
    const path_state ps0 = r->ps;
    const int forced = r->def->perturbation > 0 ? 1 : r->def->perturbation < 0 ? -1 : 0;
    /* the new branch starts next to the one that lost stability, where predictions can still meet
     * indefinite Hessians: its first branch_steps steps go without stops, one side or both */
    const int nsides = forced ? 1 : 2, m = r->def->branch_steps < r->K - k ? r->def->branch_steps : r->K - k;
    cs_status sst[2] = {CS_OK, CS_OK};
    path_state sps[2];
    bool merged = false;
    for (int i = 0; i < nsides; ++i) {
        r->ps = ps0;
        double s = forced ? forced : i == 0 ? 1.0 : -1.0;
        sst[i] = follow_side(r, q, k, m, i, s, rec, i == 1 && sst[0] == CS_OK ? r->qk : NULL, i == 0 ? r->qk : NULL,
                             &merged, r->side_rec[i], err);
        if (sst[i] < 0) return sst[i];
        sps[i] = r->ps;
        memcpy(r->side_q[i], q, sizeof(double) * (size_t)r->n);
        csi_lk_snapshot_save(r->lk, r->side_snap[i]);
    }
    int best = 0;
    if (nsides == 2 && merged) {
        /* both sides reached one state: the first side's records, with the second's work in step k */
        cs_deploy_step *b = &r->side_rec[0][0];
        const cs_deploy_step *o = &r->side_rec[1][0];
        b->iterations += o->iterations - rec->iterations, b->factorizations += o->factorizations - rec->factorizations;
        b->seconds_factor += o->seconds_factor - rec->seconds_factor;
        b->seconds_assembly += o->seconds_assembly - rec->seconds_assembly, b->seconds += o->seconds;
    } else if (nsides == 2) {
        double e0 = r->side_rec[0][m - 1].energy, e1 = r->side_rec[1][m - 1].energy;
        if (sst[1] == CS_OK && (sst[0] != CS_OK || e1 < e0 - r->def->branch_tie * fabs(e0))) best = 1;
        r->side_rec[best][m - 1].other_energy = best ? e0 : e1;
        /* the other side's work belongs to this step's cost */
        for (int j = 0; j < m; ++j) {
            const cs_deploy_step *o = &r->side_rec[1 - best][j];
            cs_deploy_step *b = &r->side_rec[best][0];
            b->iterations += o->iterations - (j == 0 ? rec->iterations : 0);
            b->factorizations += o->factorizations - (j == 0 ? rec->factorizations : 0);
            b->seconds_factor += o->seconds_factor - (j == 0 ? rec->seconds_factor : 0);
            b->seconds_assembly += o->seconds_assembly - (j == 0 ? rec->seconds_assembly : 0);
            b->seconds += o->seconds;
        }
    }
    r->ps = sps[best], r->kept = best;
    csi_lk_snapshot_restore(r->lk, r->side_snap[best], q);
    memcpy(q, r->side_q[best], sizeof(double) * (size_t)r->n);
    double s_best = forced ? forced : best == 0 ? 1.0 : -1.0;
    for (int64_t i = 0; i < r->n; ++i) r->hint[i] = s_best * r->v[i];
    st = sst[best];
    int ok = 0;
    while (ok < m && r->side_rec[best][ok].status == CS_OK) ++ok;
    *done = st == CS_OK ? m : ok + 1;
    memcpy(out, r->side_rec[best], sizeof *out * (size_t)*done);
    if (st == CS_OK && nsides == 2 && best == 0 && r->ps.have_solve) {
        /* the solver's factorization is the other side's: refactor at the kept state; its accept()
         * may re-base the state's charts and frames (round-off), so the record describes that state */
        cs_newton_report rp;
        st = cs_newton_factor_at(r->solver, q, &rp, err);
        out[*done - 1].factorizations += rp.factorizations;
        if (st == CS_OK) st = record_state(r->lk, q, r->def, &out[*done - 1], err);
    }
    cs_status ws = set_watch(r, true, err);
    return st != CS_OK ? st : ws;
}

/* ---- the deployment ------------------------------------------------------------------------ */

/* Buffers of a run (one block): vectors, snapshots and the branch-switch records. */
static cs_status alloc_run(deploy_run *r, cs_error *err)
{
    int64_t n = r->n, ns = csi_lk_snapshot_size(r->lk), bs = r->def->branch_steps;
    bool eigen = r->def->branching == CS_DEPLOY_BRANCH_EIGEN;
    int64_t nj = cs_linkage_njoints(r->lk);
    size_t nd = (size_t)(14 * n + 3 * ns) + (eigen ? (size_t)(6 * n + 4 * ns + nj + 2 * bs * (ns + n)) : 0);
    double *w = cs_malloc(sizeof(double) * nd);
    cs_deploy_step *recs = eigen ? cs_malloc(sizeof *recs * 3 * (size_t)bs) : NULL;
    if (!w || (eigen && !recs)) {
        cs_free(w), cs_free(recs);
        return cs_error_set(err, CS_ERR_NOMEM, "deploy: out of memory");
    }
    r->hint = w, r->col = w + n, r->y = w + 2 * n, r->bump = w + 3 * n, r->u = w + 4 * n, r->t = w + 5 * n;
    r->u1 = w + 6 * n, r->snap = w + 7 * n, r->qp = w + 7 * n + ns;
    r->mass = w + 8 * n + ns, r->ev = w + 9 * n + ns, r->ey = w + 10 * n + ns;
    r->iv_t0 = w + 11 * n + ns, r->iv_q1 = w + 12 * n + ns, r->iv_t1 = w + 13 * n + ns;
    r->iv_snap0 = w + 14 * n + ns, r->iv_snap1 = w + 14 * n + 2 * ns;
    memset(r->hint, 0, sizeof(double) * (size_t)n);
    if (eigen) {
        double *e = w + 14 * n + 3 * ns;
        r->v = e, r->qc = e + n, r->qt = e + 2 * n, r->side_q[0] = e + 3 * n, r->side_q[1] = e + 4 * n;
        r->csnap = e + 5 * n, r->side_snap[0] = e + 5 * n + ns, r->side_snap[1] = e + 5 * n + 2 * ns;
        r->psnap = e + 5 * n + 3 * ns, r->jd = e + 5 * n + 4 * ns, r->qk = e + 5 * n + 4 * ns + nj;
        r->step_snap[0] = r->qk + n, r->step_snap[1] = r->qk + n + bs * (ns + n);
        r->side_rec[0] = recs, r->side_rec[1] = recs + bs, r->out = recs + 2 * bs;
    }
    return CS_OK;
}

static void free_run(deploy_run *r)
{
    cs_newton_destroy(&r->solver);
    cs_linkage_modes_destroy(&r->modes);
    cs_free(r->hint);
    cs_free(r->side_rec[0]);
}

/* cs_linkage_deploy (cables false) and cs_linkage_deploy_cables (target_s their target shortening). */
static cs_status deploy(cs_linkage *lk, double *q, const cs_deploy_def *def, bool cables, double target_s,
                        cs_deploy_step *steps, cs_error *err)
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
    const bool *fixed = cs_linkage_fixed(lk);
    const double alpha0 = cables ? cs_linkage_cable_shortening(lk) : q[ib];
    const double target = cables                       ? target_s
                          : isnan(def->target_angle) ? alpha0 + def->delta_angle
                                                     : def->target_angle;
    if (cables) {
        if (cs_linkage_ncables(lk) == 0) return cs_error_set(err, CS_ERR_INVALID, "deploy: cable actuation without cables");
        if (!(target >= 0 && target < 1))
            return cs_error_set(err, CS_ERR_INVALID, "deploy: target shortening must be in [0, 1) (got %g)", target);
        if (fixed[ib])
            return cs_error_set(err, CS_ERR_INVALID, "deploy: cable actuation needs the average angle free in the mask");
    } else {
        /* both ends in (0, π), hence every step between them */
        if (!(target > 0 && target < CS_PI) || !(alpha0 > 0 && alpha0 < CS_PI))
            return cs_error_set(err, CS_ERR_INVALID, "deploy: average angle must stay in (0, 180) deg: start %g deg, "
                                "target %g deg", alpha0 / CS_DEG, target / CS_DEG);
        if (!fixed[ib]) return cs_error_set(err, CS_ERR_INVALID, "deploy: the average angle must be fixed in the mask");
    }
    const int K = def->steps;
    if (steps) {
        for (int k = 0; k < K; ++k) steps[k] = cs_deploy_step_none();
    }
    deploy_run r;
    memset(&r, 0, sizeof r);
    r.lk = lk, r.def = def, r.n = n, r.ib = ib, r.K = K, r.cables = cables;
    r.alpha0 = alpha0, r.target = target, r.delta = (target - alpha0) / K;
    if ((st = alloc_run(&r, err)) != CS_OK) return st;
    cs_model model = cs_linkage_model(lk);
    build_bump(lk, q, fixed, r.bump);
    r.diag = joint_box_diagonal(lk, q);
    const bool bump = def->branching == CS_DEPLOY_BRANCH_BUMP;
    r.amp = bump ? def->perturbation * (def->perturbation_relative ? r.diag : 1.0) : 0.0;
    r.ps.bumped = r.amp == 0;
    r.ps.lam = r.ps.lam_a = r.ps.fold = NAN;
    /* Bump branching leaves saddles along the bump's side (up or down); without a bump the solver
     * stays on the symmetric branch and reports its instability instead of picking a side at random.
     * Eigen branching stops its correctors at critical points and takes the side there itself. */
    for (int64_t i = 0; i < n; ++i) r.hint[i] = r.amp * r.bump[i];
    cs_newton_def nd = def->newton;
    nd.negative_curvature = def->newton.negative_curvature && (r.amp != 0 || !bump);
    nd.escape_hint = r.hint;
    nd.stop_on_indefinite = false;
    /* the start solve stays where it is on a symmetric saddle (no negative-curvature steps) */
    cs_newton_def nd0 = nd;
    nd0.negative_curvature = bump && nd.negative_curvature;
    r.solver = cs_newton_create(&model, fixed, &nd0, err);
    if (!r.solver) {
        st = err->status;
        goto done;
    }
    r.ps.stable = true;
    /* The first step's tangent needs a factorization at the start point. */
    if (def->predictor) {
        st = cs_newton_solve(r.solver, q, &r.rep, err);
        if (def->start_report) *def->start_report = r.rep;
        if (st != CS_OK) {
            char msg[CS_ERROR_MSG_LEN];
            snprintf(msg, sizeof msg, "%s", err->message);
            if (cables) cs_error_set(err, st, "deploy: equilibrium at the start shortening %.6g: %s", alpha0, msg);
            else cs_error_set(err, st, "deploy: equilibrium at the start angle %.6g deg: %s", alpha0 / CS_DEG, msg);
            goto done;
        }
        r.ps.have_solve = true, r.ps.stable = r.rep.stable;
    }
    if ((st = cs_newton_set_def(r.solver, &nd, err)) != CS_OK || (st = set_watch(&r, true, err)) != CS_OK) goto done;
    /* the start of the jump checks (header note "Limit points") */
    r.ps.a0 = param(&r, q), r.ps.e0 = cs_linkage_energy(lk, q, NULL);
    r.stiffness_volume = cs_linkage_stiffness_volume(lk);
    if ((st = cs_linkage_torque(lk, q, &r.ps.tau0, err)) != CS_OK) goto done;
    if (cables) r.ps.tau0 = cs_linkage_cable_shortening_force(lk, q);
    /* adaptive stepping starts at the output spacing, at most 1/6 of the deployment (the examples' six steps) */
    /* bump branching steps as fixed stepping does: its bump and its escapes from saddles act once
     * per step, on the states its fixed steps reach (shorter steps relax the bump away) */
    r.adaptive = def->stepping == CS_DEPLOY_STEP_ADAPTIVE && def->branching == CS_DEPLOY_BRANCH_EIGEN;
    /* interpolation needs the ᾱ column of q and charts that csi_lk_chart_rebase knows (no tilted
     * sliding supports' charts) */
    r.interp = r.adaptive && def->outputs == CS_DEPLOY_OUTPUT_INTERPOLATED && !cables && !csi_lk_chart_scratch(lk, 0);
    r.h = copysign(fmin(fabs(r.delta), fabs(target - alpha0) / ADAPTIVE_FIRST_FRACTION), r.delta);
    r.h_min = fabs(r.h) / (double)(1 << ADAPTIVE_HALVINGS);
    r.h_crit = fabs(r.h) / (double)(1 << CRITICAL_HALVINGS);
    cs_deploy_step one;
    for (int k = 0; k < K;) {
        /* one step, or the steps of a branch switch at a critical point met in it */
        int count = 1;
        const cs_deploy_step *recs = &one;
        st = run_step(&r, q, k, &one, err);
        if (st == CS_OK && r.critical) {
            /* the branch switch's steps land on their output angles (both sides compared there) */
            bool interp = r.interp;
            r.interp = false;
            st = branch_switch(&r, q, k, &one, r.out, &count, err), recs = r.out;
            r.interp = interp;
        }
        /* Within a branch switch's steps the callback sees the linkage at each step's state (its
         * snapshot); the state reached (frames as the solver left them: a refactorization re-accepts
         * it) is kept aside (scratch of the branch switch, free now) and put back after. */
        bool moved = false;
        if (recs != &one && def->progress && count > 1) {
            csi_lk_snapshot_save(lk, r.psnap);
            memcpy(r.qk, q, sizeof(double) * (size_t)n);
        }
        for (int j = 0; j < count; ++j) {
            if (steps) steps[k + j] = recs[j];
            if (recs[j].status != CS_OK || !def->progress) continue;
            if (recs != &one && j < count - 1) {
                const double *slot = r.step_snap[r.kept] + (size_t)j * (size_t)(csi_lk_snapshot_size(lk) + n);
                csi_lk_snapshot_restore(lk, slot, q);
                moved = true;
            } else if (moved) {
                csi_lk_snapshot_restore(lk, r.psnap, q);
                memcpy(q, r.qk, sizeof(double) * (size_t)n);
                moved = false;
            }
            if (!def->progress(def->progress_ctx, k + j, K, &recs[j])) {
                /* a stop leaves the linkage at the step it stopped after */
                st = cs_error_set(err, CS_NOT_CONVERGED, "deploy: stopped by callback after step %d/%d", k + j + 1, K);
                goto done;
            }
        }
        if (moved) {
            csi_lk_snapshot_restore(lk, r.psnap, q);
            memcpy(q, r.qk, sizeof(double) * (size_t)n);
        }
        if (r.at_interp) { /* back to the interval's end, where the solver is */
            csi_lk_snapshot_restore(lk, r.iv_snap1, q);
            r.at_interp = false;
        }
        if (st != CS_OK) {
            /* q and the linkage are at the last converged state (step_to restores them) */
            char msg[CS_ERROR_MSG_LEN];
            snprintf(msg, sizeof msg, "%s", err->message);
            if (cables)
                cs_error_set(err, st, "deploy: step %d/%d (shortening %.6g) failed: %s", k + count, K,
                             step_angle(&r, k + count - 1), msg);
            else
                cs_error_set(err, st, "deploy: step %d/%d (average angle %.6g deg) failed: %s", k + count, K,
                             step_angle(&r, k + count - 1) / CS_DEG, msg);
            goto done;
        }
        k += count;
    }
    if (!r.ps.stable)
        st = cs_error_set(err, CS_NOT_POSDEF, "deploy: the final state (average angle %.6g deg) is not stable",
                          q[ib] / CS_DEG);
done:
    free_run(&r);
    return st;
}

cs_status cs_linkage_deploy(cs_linkage *lk, double *q, const cs_deploy_def *def, cs_deploy_step *steps,
                            cs_error *err)
{
    return deploy(lk, q, def, false, NAN, steps, err);
}

cs_status cs_linkage_deploy_cables(cs_linkage *lk, double *q, double target_shortening, const cs_deploy_def *def,
                                   cs_deploy_step *steps, cs_error *err)
{
    return deploy(lk, q, def, true, target_shortening, steps, err);
}
