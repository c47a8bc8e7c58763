/* The studio's long jobs (docs/studio.md "Jobs"): a design optimization towards a target (thesis
 * §3.5, §4.7: the interactive tool hands the design to the optimizer and shows the result), the
 * flat layout of a surface (its planarization, §3.6, as `cshell flatten`), inverse design as
 * `cshell inverse` (that layout optimized towards the same surface, §3.6–3.7) and a structural
 * analysis of the deployed state (self-weight or a cshell.loads/1 file, with its vibration modes
 * and optionally the load ramp). Each runs on the solver thread through the library calls the
 * CLI's `optimize`, `flatten`, `inverse` and `analyze` use, reports its progress through the
 * hooks, and stops when they say so: the optimizers at their next iteration
 * (cs_design_optimize_def.on_iteration, cs_flatten_def.on_iteration), the analysis at its next
 * Newton iteration, eigen-solver step or ramp step (cs_newton_def.cancel, cs_eigen_def.cancel). A
 * job never leaves the session changed unless it succeeds. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "session_impl.h"

#define JOB_MAX_ITERATIONS 1000
#define JOB_MAX_MODES 20
#define JOB_DEFAULT_ITERATIONS 30

typedef struct job_ctx {
    const cs_studio_job_hooks *h;
    const char *kind;
    double t0;
    int64_t max_iterations;
    bool stopped;
} job_ctx;

/* Report progress (consumed; elapsed added); false when the job is to stop. */
static bool report(job_ctx *c, json_t *progress)
{
    json_object_set_new(progress, "kind", json_string(c->kind));
    json_object_set_new(progress, "elapsed", csi_studio_num(cs_clock_seconds() - c->t0));
    char *text = json_dumps(progress, JSON_COMPACT | JSON_REAL_PRECISION(10));
    json_decref(progress);
    if (c->h && c->h->report && !c->h->report(c->h->ctx, text ? text : "{}")) c->stopped = true;
    cs_free(text);
    return !c->stopped;
}

/* A progress report of an optimizer's iteration (its stage, iteration and objective). */
static json_t *iteration_progress(const job_ctx *c, const char *stage, int64_t iteration, double objective)
{
    return json_pack("{sssIsIso}", "stage", stage, "iteration", (json_int_t)iteration, "max_iterations",
                     (json_int_t)c->max_iterations, "objective", csi_studio_num(objective));
}

/* The cancel hook of the solvers (cs_newton_def.cancel, cs_eigen_def.cancel): true once the job is
 * to stop. */
static bool job_cancelled(void *ctx)
{
    job_ctx *c = ctx;
    if (!c->stopped && c->h && c->h->cancelled && c->h->cancelled(c->h->ctx)) c->stopped = true;
    return c->stopped;
}

static bool stage(job_ctx *c, const char *name)
{
    return report(c, json_pack("{ss}", "stage", name));
}

static void cancelled(job_ctx *c, int64_t id, cs_studio_reply *r)
{
    cs_studio_reply_error(r, 409, "cancelled", id, "%s job cancelled", c->kind);
}

/* An integer member in [lo, hi] (def when absent); false when present and not one. */
static bool member_int(json_t *o, const char *key, int64_t lo, int64_t hi, int64_t def, int64_t *out)
{
    json_t *v = json_object_get(o, key);
    *out = v ? (int64_t)json_integer_value(v) : def;
    return !v || (json_is_integer(v) && *out >= lo && *out <= hi);
}

/* A file given as a JSON object or as its text: the text (cs_free it), or NULL when v is neither. */
static char *file_text(json_t *v)
{
    if (json_is_string(v)) return cs_strdup(json_string_value(v));
    return json_is_object(v) ? json_dumps(v, JSON_COMPACT | JSON_REAL_PRECISION(17)) : NULL;
}

/* ---------------------------------------------------------------------------------- */
/* Optimization */

typedef struct opt_job {
    job_ctx *c;
    cs_trimesh *mesh;          /* the target surface, or NULL */
    cs_linkage_file *tfile;    /* the target design's linkage, or NULL */
    cs_linkage *tlk;
    double *positions, *weights;
    cs_target *target;
    const cs_design_file *design; /* the design to optimize: the current one, or an inverse design's layout */
    const cs_linkage_file *file;  /* the linkage file of its topology (perturbation, deployment) */
    int64_t njoints;
    cs_linkage_file *lfile;    /* its linkage file */
    cs_linkage *lk;            /* the optimizer's linkage (the current design's flat one) */
    cs_design_optimizer *opt;
    double alpha;
} opt_job;

static void opt_job_free(opt_job *o)
{
    cs_design_optimizer_destroy(&o->opt);
    cs_linkage_destroy(&o->lk);
    cs_linkage_file_destroy(&o->lfile);
    cs_target_destroy(&o->target);
    cs_linkage_destroy(&o->tlk);
    cs_linkage_file_destroy(&o->tfile);
    cs_trimesh_destroy(&o->mesh);
    cs_free(o->positions), cs_free(o->weights);
}

/* The joint positions of the target design's deployed state (its saved state, else deployed to its
 * deployment angle as `cshell optimize` deploys a target), and its average opening angle. */
static cs_status target_design(opt_job *o, const char *text, int64_t nj, cs_error *err)
{
    char source[] = "target.design";
    json_t *root = json_loads(text, 0, NULL);
    const char *format = json_string_value(json_object_get(root, "format"));
    bool design = format && strcmp(format, CS_DESIGN_FORMAT) == 0;
    json_decref(root);
    cs_design_file *d = design ? cs_design_file_parse(text, source, err) : NULL;
    o->tfile = design ? (d ? cs_design_file_linkage(d, err) : NULL) : cs_linkage_file_parse(text, source, err);
    cs_design_file_destroy(&d);
    if (!o->tfile || !(o->tlk = cs_linkage_file_create(o->tfile, err))) return err->status;
    if (cs_linkage_njoints(o->tlk) != nj)
        return cs_error_set(err, CS_ERR_INVALID, "target.design: %lld joints, the design has %lld",
                            (long long)cs_linkage_njoints(o->tlk), (long long)nj);
    int64_t ia = cs_linkage_average_angle_index(o->tlk);
    if (ia < 0) return cs_error_set(err, CS_ERR_INVALID, "target.design: no average opening angle");
    if (!cs_linkage_file_has_state(o->tfile)) {
        cs_linkage_deployment dep = cs_linkage_file_deployment(o->tfile);
        double start = cs_linkage_state(o->tlk)[ia], goal = isnan(dep.angle) ? start + dep.delta : dep.angle;
        if (!isfinite(goal))
            return cs_error_set(err, CS_ERR_INVALID, "target.design: neither a saved state nor a deployment angle");
        cs_deploy_def dd = cs_deploy_def_default();
        dd.target_angle = goal, dd.steps = dep.steps, dd.perturbation = dep.perturbation;
        dd.branching = CS_DEPLOY_BRANCH_BUMP;
        int64_t n = cs_linkage_nvars(o->tlk);
        double *q = cs_malloc(sizeof(double) * (size_t)n);
        if (!q) return cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
        memcpy(q, cs_linkage_state(o->tlk), sizeof(double) * (size_t)n);
        cs_status st = cs_linkage_deploy(o->tlk, q, &dd, NULL, err);
        cs_free(q);
        if (st != CS_OK) return st == CS_NOT_POSDEF ? cs_error_set(err, st, "target.design: its deployment is not stable") : st;
    }
    if (!(o->positions = cs_malloc(sizeof(double) * (size_t)(3 * nj))))
        return cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    const double *x = cs_linkage_state(o->tlk);
    cs_linkage_joint_positions(o->tlk, x, o->positions);
    if (isnan(o->alpha)) o->alpha = x[ia];
    return CS_OK;
}

/* The design's target weights per joint in o->weights. */
static cs_status opt_weights(opt_job *o, cs_error *err)
{
    const cs_design_file *f = o->design;
    const cs_design *d = cs_design_file_design(f);
    if (!o->weights && !(o->weights = cs_calloc((size_t)(o->njoints + 1), sizeof(double))))
        return cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    for (int64_t node = 0; node < cs_design_nnodes(d); ++node)
        if (cs_design_node_joint(d, node) >= 0) o->weights[cs_design_node_joint(d, node)] = cs_design_file_target_weights(f)[node];
    return CS_OK;
}

/* A surface target: the mesh (taken) with the design's target weights. */
static cs_status opt_mesh_target(opt_job *o, cs_trimesh *mesh, cs_error *err)
{
    o->mesh = mesh;
    cs_status st = opt_weights(o, err);
    if (st != CS_OK) return st;
    cs_target_def td = cs_target_def_default();
    td.length_scale = 1, td.njoints = o->njoints, td.mesh = o->mesh, td.surface_weights = o->weights;
    return (o->target = cs_target_create(&td, err)) ? CS_OK : err->status;
}

/* The target of body.target: {"obj": OBJ text} or {"design": a design or linkage file}. */
static cs_status opt_target(opt_job *o, json_t *t, cs_error *err)
{
    json_t *obj = json_object_get(t, "obj"), *des = json_object_get(t, "design");
    if (!json_is_object(t) || (!obj) == (!des))
        return cs_error_set(err, CS_ERR_INVALID, "target: expected {\"obj\": OBJ text} or {\"design\": a design}");
    if (obj) {
        if (!json_is_string(obj)) return cs_error_set(err, CS_ERR_INVALID, "target.obj: expected the OBJ file's text");
        cs_trimesh *mesh = cs_trimesh_parse_obj_text(json_string_value(obj), "target.obj", NULL, err);
        return mesh ? opt_mesh_target(o, mesh, err) : err->status;
    }
    char *text = file_text(des);
    cs_status st = text ? target_design(o, text, o->njoints, err)
                        : cs_error_set(err, CS_ERR_INVALID, "target.design: expected a design or linkage file");
    cs_free(text);
    if (st == CS_OK) st = opt_weights(o, err);
    if (st != CS_OK) return st;
    cs_target_def td = cs_target_def_default();
    td.length_scale = 1, td.njoints = o->njoints, td.positions = o->positions, td.position_weights = o->weights;
    return (o->target = cs_target_create(&td, err)) ? CS_OK : err->status;
}

/* The start deployment buckles to the side of the flat plane the target lies on (as `cshell
 * optimize` without --up/--down), unless the design gives a perturbation. */
static double opt_perturbation(const opt_job *o)
{
    double p = cs_linkage_file_perturbation(o->file, 0);
    if (p != 0) return p;
    int64_t nj = o->njoints;
    double zflat = 0, ztarget = 0, lo[3], hi[3];
    for (int64_t j = 0; j < nj; ++j) zflat += cs_linkage_file_def(o->file)->joint_positions[3 * j + 2] / (double)nj;
    if (o->mesh) cs_trimesh_bbox(o->mesh, lo, hi), ztarget = 0.5 * (lo[2] + hi[2]);
    else
        for (int64_t j = 0; j < nj; ++j) ztarget += o->positions[3 * j + 2] / (double)nj;
    return cs_linkage_file_perturbation(o->file, ztarget >= zflat ? 1 : -1);
}

static bool on_iteration(void *ctx, const cs_design_optimize_row *row)
{
    opt_job *o = ctx;
    json_t *p = iteration_progress(o->c, "optimize", row->iteration, row->objective);
    json_object_set_new(p, "terms", json_pack("{sososo}", "energy", csi_studio_num(row->energy_term), "target",
                                              csi_studio_num(row->target_term), "regularization",
                                              csi_studio_num(row->regularization)));
    json_object_set_new(p, "min_angle_deg", csi_studio_num(row->min_angle / CS_DEG));
    json_object_set_new(p, "angle_deg", csi_studio_num(row->alpha / CS_DEG));
    json_object_set_new(p, "solves", json_integer(row->evaluations));
    return report(o->c, p);
}

/* x ← R x + t for n points (motion: R row-major, then t). */
static void move_points(const double *motion, double *x, int64_t n)
{
    for (int64_t i = 0; motion && i < n; ++i) {
        double *p = x + 3 * i, y[3];
        for (int r = 0; r < 3; ++r) y[r] = motion[3 * r] * p[0] + motion[3 * r + 1] * p[1] + motion[3 * r + 2] * p[2] + motion[9 + r];
        memcpy(p, y, sizeof y);
    }
}

/* Per rod vertex of a deployed state its distance to the target: to the surface, or to the target
 * design's vertex when the two have the same vertices (else NAN); per joint dev. motion (R, t; NULL:
 * none) first moves the state rigidly. */
static cs_status opt_deviations(const opt_job *o, cs_linkage *lk, const double *motion, double *vertex, double *joint,
                                cs_error *err)
{
    int64_t nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk), nv = cs_linkage_von_mises_count(lk);
    double *joints = cs_malloc(sizeof(double) * (size_t)(3 * nj)), *pts = cs_malloc(sizeof(double) * (size_t)(3 * nv));
    cs_status st = joints && pts ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    if (st == CS_OK) cs_linkage_joint_positions(lk, cs_linkage_state(lk), joints), move_points(motion, joints, nj);
    if (st == CS_OK) st = cs_target_deviations(o->target, joints, joint, err);
    for (int64_t seg = 0, v = 0; st == CS_OK && seg < ns; ++seg) {
        int64_t n = cs_rod_nvertices(cs_linkage_segment_rod(lk, seg));
        memcpy(pts + 3 * v, cs_linkage_segment_state(lk, seg), sizeof(double) * (size_t)(3 * n));
        move_points(motion, pts + 3 * v, n);
        v += n;
    }
    cs_target *vt = NULL;
    if (st == CS_OK && o->mesh) { /* the surface distance of every vertex */
        cs_target_def td = cs_target_def_default();
        td.length_scale = 1, td.njoints = nv, td.mesh = o->mesh;
        vt = cs_target_create(&td, err);
        st = vt ? cs_target_deviations(vt, pts, vertex, err) : err->status;
    } else if (st == CS_OK) {
        bool same = cs_linkage_nsegments(o->tlk) == ns;
        for (int64_t seg = 0; same && seg < ns; ++seg)
            same = cs_rod_nvertices(cs_linkage_segment_rod(o->tlk, seg)) == cs_rod_nvertices(cs_linkage_segment_rod(lk, seg));
        for (int64_t seg = 0, v = 0; seg < ns; ++seg) {
            int64_t n = cs_rod_nvertices(cs_linkage_segment_rod(lk, seg));
            const double *x = same ? cs_linkage_segment_state(o->tlk, seg) : NULL;
            for (int64_t i = 0; i < n; ++i, ++v) {
                const double *a = pts + 3 * v;
                vertex[v] = x ? hypot(hypot(a[0] - x[3 * i], a[1] - x[3 * i + 1]), a[2] - x[3 * i + 2]) : NAN;
            }
        }
    }
    cs_target_destroy(&vt);
    cs_free(joints), cs_free(pts);
    return st;
}

/* The optimized design as the new base design, its deployed state the start of the next deployment
 * (as after an edit: same variables). */
static cs_status opt_adopt(opt_job *o, cs_studio_session *s, cs_error *err)
{
    char *text = cs_design_file_format_q(o->design, cs_design_optimizer_best_q(o->opt), err);
    if (!text || csi_studio_set_current(s, text, "optimized design", true, err) != CS_OK) return err->status;
    cs_linkage *olk = cs_design_opt_linkage(cs_design_optimizer_problem(o->opt));
    if (cs_linkage_nvars(olk) != cs_linkage_nvars(s->lk) || cs_linkage_nparams(olk) != cs_linkage_nparams(s->lk))
        return CS_OK;
    cs_linkage_snapshot *from = cs_linkage_snapshot_create(olk, err);
    s->warm = from ? cs_linkage_snapshot_create(s->lk, err) : NULL;
    s->warm_params = cs_malloc(sizeof(double) * (size_t)(cs_linkage_nparams(olk) + 1));
    int64_t n = 0;
    const double *data = from ? cs_linkage_snapshot_data(from, &n) : NULL;
    cs_status st = s->warm && s->warm_params ? cs_linkage_snapshot_set_data(s->warm, data, n, err)
                                             : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    cs_linkage_snapshot_destroy(&from);
    if (st != CS_OK) {
        cs_linkage_snapshot_destroy(&s->warm);
        cs_free(s->warm_params), s->warm_params = NULL;
        return st;
    }
    cs_linkage_params_get(olk, s->warm_params);
    s->warm_alpha = cs_linkage_state(olk)[cs_linkage_average_angle_index(olk)];
    return CS_OK;
}

/* The result: how the run ended, its history, the optimized design's summary and its deployed
 * state with the deviation from the target: the equilibrium of the adopted design settled from the
 * optimizer's (which the optimizer's attraction term pulls towards the target, thesis §3.5), as the
 * next deployment answers it; the optimizer's own when that fails. */
static json_t *opt_result(opt_job *o, cs_studio_session *s, const cs_opt_report *rep, int64_t id, cs_error *err)
{
    cs_design_opt_eval ev;
    cs_linkage *olk = cs_design_opt_linkage(cs_design_optimizer_problem(o->opt)), *lk = olk;
    if (cs_design_optimizer_settle(o->opt, &ev, err) != CS_OK || opt_adopt(o, s, err) != CS_OK) return NULL;
    int64_t work[2] = {0, 0};
    cs_error serr;
    bool settled = s->warm && csi_studio_settle(s, work, &serr) == CS_OK;
    if (settled) lk = s->lk, s->deployed = true;
    int64_t nv = cs_linkage_von_mises_count(lk), nj = cs_linkage_njoints(lk);
    double *vdev = cs_malloc(sizeof(double) * (size_t)(nv + 1)), *jdev = cs_malloc(sizeof(double) * (size_t)(nj + 1));
    double *vm = cs_malloc(sizeof(double) * (size_t)(nv + 1)), vmax = NAN;
    double *pa = cs_malloc(sizeof(double) * (size_t)(6 * nj + 1)), motion[12], shift = 0;
    cs_status st = vdev && jdev && vm && pa ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    if (st == CS_OK && settled) {
        /* the settled state is placed by the deployment's pin, the optimizer's by its attraction to
         * the target: compare shapes, the settled one moved rigidly onto the optimizer's (Horn) */
        cs_linkage_joint_positions(olk, cs_linkage_state(olk), pa);
        cs_linkage_joint_positions(lk, cs_linkage_state(lk), pa + 3 * nj);
        shift = cs_align_rigid(pa, pa + 3 * nj, nj, motion, motion + 9);
    }
    if (st == CS_OK) st = opt_deviations(o, lk, settled ? motion : NULL, vdev, jdev, err);
    if (st == CS_OK)
        st = cs_linkage_von_mises(lk, cs_linkage_state(lk), cs_linkage_file_stress(s->file), vm, &vmax, err);
    json_t *out = NULL;
    if (st == CS_OK) {
        out = csi_studio_state_geometry(lk, vm);
        csi_studio_rod_field(json_object_get(out, "rods"), lk, "deviation", vdev);
        double dmax = 0, dsum = 0;
        json_t *jd = json_array();
        for (int64_t j = 0; j < nj; ++j)
            dmax = fmax(dmax, jdev[j]), dsum += jdev[j], json_array_append_new(jd, csi_studio_num(jdev[j]));
        json_object_set_new(out, "joint_deviation", jd);
        json_object_set_new(out, "max_deviation", csi_studio_num(dmax));
        json_object_set_new(out, "mean_deviation", csi_studio_num(nj > 0 ? dsum / (double)nj : NAN));
        json_object_set_new(out, "max_von_mises", csi_studio_num(vmax));
        json_object_set_new(out, "state", json_string(settled ? "deployed" : "optimizer"));
        /* the rms joint distance between the settled state (aligned) and the optimizer's */
        json_object_set_new(out, "aligned_rms", csi_studio_num(settled ? shift : 0.0));
        json_object_set_new(out, "energy", csi_studio_num(cs_linkage_energy(lk, cs_linkage_state(lk), NULL)));
        json_object_set_new(out, "optimizer_energy", csi_studio_num(ev.energy));
        json_object_set_new(out, "objective", csi_studio_num(ev.objective));
        json_object_set_new(out, "angle_deg",
                            csi_studio_num(cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)] / CS_DEG));
    }
    cs_free(vdev), cs_free(jdev), cs_free(vm), cs_free(pa);
    if (!out) return NULL;
    int64_t n = 0;
    const cs_design_optimize_row *rows = cs_design_optimizer_history(o->opt, &n);
    json_t *hist = json_array();
    for (int64_t k = 0; k < n; ++k)
        json_array_append_new(hist, json_pack("[Iooooo]", (json_int_t)rows[k].iteration, csi_studio_num(rows[k].objective),
                                              csi_studio_num(rows[k].energy_term), csi_studio_num(rows[k].target_term),
                                              csi_studio_num(rows[k].regularization),
                                              csi_studio_num(rows[k].alpha / CS_DEG)));
    json_object_set_new(out, "kind", json_string("optimize"));
    if (id >= 0) json_object_set_new(out, "id", json_integer(id));
    json_object_set_new(out, "field", json_string("deviation"));
    json_object_set_new(out, "outcome", json_string(cs_opt_status_name(rep->status)));
    json_object_set_new(out, "message", json_string(rep->message));
    json_object_set_new(out, "iterations", json_integer(rep->iterations));
    json_object_set_new(out, "history", hist);
    json_object_set_new(out, "summary", csi_studio_design_summary(s));
    return out;
}

/* The options of an optimization (max_iterations: key, in [1, JOB_MAX_ITERATIONS]; angle, w_target,
 * w_fairness: NAN when absent). */
typedef struct opt_options {
    int64_t max_iterations;
    double angle, w_target, w_fairness;
} opt_options;

static cs_status opt_parse(json_t *root, const char *iterations_key, opt_options *op, cs_error *err)
{
    *op = (opt_options){0, NAN, NAN, NAN};
    json_t *a = json_object_get(root, "angle"), *wt = json_object_get(root, "w_target");
    json_t *wf = json_object_get(root, "w_fairness");
    if (!member_int(root, iterations_key, 1, JOB_MAX_ITERATIONS, JOB_DEFAULT_ITERATIONS, &op->max_iterations))
        return cs_error_set(err, CS_ERR_INVALID, "%s: expected an integer in [1, %d]", iterations_key, JOB_MAX_ITERATIONS);
    if (a && !(json_is_number(a) && (op->angle = json_number_value(a)) > 0 && op->angle < 180))
        return cs_error_set(err, CS_ERR_INVALID, "angle: expected a number of degrees in (0, 180)");
    if ((wt && !(json_is_number(wt) && (op->w_target = json_number_value(wt)) >= 0)) ||
        (wf && !(json_is_number(wf) && (op->w_fairness = json_number_value(wf)) >= 0)))
        return cs_error_set(err, CS_ERR_INVALID, "w_target, w_fairness: expected numbers >= 0");
    return CS_OK;
}

/* The target (body.target, or mesh when not NULL: taken) and the deployment angle of the
 * optimization: the option's, else the design's, else a target design's (opt_target). */
static cs_status opt_prepare(opt_job *o, const opt_options *op, json_t *target, cs_trimesh *mesh, cs_error *err)
{
    o->alpha = !isnan(op->angle) ? op->angle * CS_DEG : cs_linkage_file_deployment(o->file).angle;
    cs_status st = mesh ? opt_mesh_target(o, mesh, err) : opt_target(o, target, err);
    if (st == CS_OK && !(o->alpha > 0 && o->alpha < CS_PI))
        st = cs_error_set(err, CS_ERR_INVALID, "angle: the design has no deployment angle: give one");
    return st;
}

/* Run the accepted optimization o (design, target and angle set) to its result in r, with the members
 * of extra (consumed; NULL: none) added: the library's defaults of `cshell optimize` with op's
 * options; the best design becomes the base design. */
static void opt_run(opt_job *o, cs_studio_session *s, const opt_options *op, json_t *extra, int64_t id, cs_studio_reply *r)
{
    job_ctx *c = o->c;
    cs_error err;
    cs_error_clear(&err);
    c->max_iterations = op->max_iterations;
    cs_design_optimize_def dd = cs_design_optimize_def_default();
    if (!isnan(op->w_target)) dd.problem.w_target = op->w_target;
    if (!isnan(op->w_fairness)) dd.w_fairness = op->w_fairness;
    dd.problem.deploy.perturbation = opt_perturbation(o);
    dd.optimizer.max_iterations = op->max_iterations;
    dd.hessian_products = false; /* L-BFGS, as `cshell optimize` by default (docs/optimize.md) */
    dd.symmetry = cs_design_file_symmetry(o->design);
    dd.on_iteration = on_iteration, dd.ctx = o;
    cs_joint_potential pot = cs_target_joint_potential(o->target);
    cs_opt_report rep;
    memset(&rep, 0, sizeof rep);
    json_t *out = NULL;
    if (stage(c, "start deployment") && (o->lfile || (o->lfile = cs_design_file_linkage(o->design, &err))) &&
        (o->lk || (o->lk = cs_linkage_file_create(o->lfile, &err))) &&
        (o->opt = cs_design_optimizer_create(cs_design_file_design(o->design), cs_design_file_q(o->design), o->lk,
                                             o->alpha, &pot, &dd, &err))) {
        cs_status st = cs_design_optimizer_run(o->opt, &rep, &err);
        if (st >= 0 && rep.status != CS_OPT_ERROR && !c->stopped && stage(c, "result")) {
            cs_error_clear(&err);
            out = opt_result(o, s, &rep, id, &err);
        }
    }
    if (out && extra) json_object_update(out, extra);
    json_decref(extra);
    if (c->stopped) json_decref(out), cancelled(c, id, r);
    else if (out) csi_studio_reply_json(r, out);
    else cs_studio_reply_error(r, err.status == CS_ERR_NOMEM ? 500 : 422, cs_status_name(err.status ? err.status : CS_NOT_CONVERGED),
                               id, "optimize: %s", err.message[0] ? err.message : rep.message);
}

static void job_optimize(cs_studio_session *s, json_t *root, int64_t id, job_ctx *c, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    opt_job o = {.c = c, .alpha = NAN, .file = s->file, .njoints = cs_linkage_njoints(s->lk)};
    opt_options op;
    cs_status st = CS_OK;
    if (!(o.design = csi_studio_design(s, &err)))
        st = err.status ? err.status : cs_error_set(&err, CS_ERR_INVALID, "optimize: needs a design (cshell.design/1), not a linkage");
    if (st == CS_OK) st = opt_parse(root, "max_iterations", &op, &err);
    if (st == CS_OK) st = opt_prepare(&o, &op, json_object_get(root, "target"), NULL, &err);
    if (st != CS_OK) {
        csi_studio_reply_status(r, &err, id);
        opt_job_free(&o);
        return;
    }
    if (c->h && c->h->accepted) c->h->accepted(c->h->ctx, c->kind);
    opt_run(&o, s, &op, NULL, id, r);
    opt_job_free(&o);
}

/* ---------------------------------------------------------------------------------- */
/* Inverse design: the flat layout whose deployment approximates a surface (the planarization of
 * `cshell flatten`, cs_flatten), and the chained job of `cshell inverse`: that layout's design
 * optimized towards the same surface */

typedef struct flat_job {
    job_ctx *c;
    const char *stage;     /* the stage its iterations report */
    cs_surface *surface;
    cs_trimesh *mesh;      /* the OBJ surface's mesh (its chart), or NULL */
    cs_flatten_def fd;
    cs_design_write_def w; /* the layout's design file (the beams of fd) */
    cs_flatten_result res;
    bool solved;
} flat_job;

static void flat_job_free(flat_job *f)
{
    if (f->solved) cs_flatten_result_free(&f->res);
    cs_surface_destroy(&f->surface);
    cs_trimesh_destroy(&f->mesh);
}

static bool on_plan_iteration(void *ctx, const cs_opt_iteration *it)
{
    flat_job *f = ctx;
    json_t *p = iteration_progress(f->c, f->stage, it->iteration, it->f);
    json_object_set_new(p, "max_violation", csi_studio_num(it->max_violation));
    return report(f->c, p);
}

/* The target surface of body.surface: {"obj": OBJ text} or {"surface": a cshell.surface/1 file}. */
static cs_status flat_surface(flat_job *f, json_t *t, cs_error *err)
{
    json_t *obj = json_object_get(t, "obj"), *sf = json_object_get(t, "surface");
    if (!json_is_object(t) || (!obj) == (!sf))
        return cs_error_set(err, CS_ERR_INVALID, "surface: expected {\"obj\": OBJ text} or {\"surface\": a cshell.surface/1 file}");
    if (obj) {
        if (!json_is_string(obj)) return cs_error_set(err, CS_ERR_INVALID, "surface.obj: expected the OBJ file's text");
        f->mesh = cs_trimesh_parse_obj_text(json_string_value(obj), "surface.obj", NULL, err);
        f->surface = f->mesh ? cs_planarize_mesh_surface(f->mesh, "surface.obj", err) : NULL;
    } else {
        char *text = file_text(sf);
        f->surface = text ? cs_surface_parse(text, "surface.surface", err) : NULL;
        if (!text) cs_error_set(err, CS_ERR_INVALID, "surface.surface: expected a cshell.surface/1 file");
        cs_free(text);
    }
    return f->surface ? CS_OK : err->status;
}

/* The planarization's options of body (as `cshell flatten`'s): topology, rows, cols, control_points,
 * the optimizer's iterations (member iterations_key) and the beams (design: young GPa, poisson,
 * density, width and thickness mm, edges_per_segment, deploy_steps), into f->fd and f->w. */
static cs_status flat_options(json_t *root, const char *iterations_key, flat_job *f, cs_error *err)
{
    cs_flatten_def *fd = &f->fd;
    cs_design_write_def *w = &f->w;
    const char *topo = json_string_value(json_object_get(root, "topology"));
    int64_t rows = 0, cols = 0, k = 0, edges = 0, steps = 0, iterations = 0;
    json_t *mat = json_object_get(root, "design");
    if (json_object_get(root, "topology") && !(topo && cs_plan_topology_from_name(topo, &fd->plan.topology)))
        return cs_error_set(err, CS_ERR_INVALID, "topology: expected \"a\" or \"b\"");
    if (!member_int(root, "rows", 2, 200, fd->plan.rows, &rows) || !member_int(root, "cols", 2, 200, fd->plan.cols, &cols))
        return cs_error_set(err, CS_ERR_INVALID, "rows, cols: expected integers in [2, 200]");
    if (!member_int(root, "control_points", 0, 8, fd->control_points, &k))
        return cs_error_set(err, CS_ERR_INVALID, "control_points: expected an integer in [0, 8]");
    if (!member_int(root, iterations_key, 1, JOB_MAX_ITERATIONS, 200, &iterations))
        return cs_error_set(err, CS_ERR_INVALID, "%s: expected an integer in [1, %d]", iterations_key, JOB_MAX_ITERATIONS);
    if (mat && !json_is_object(mat)) return cs_error_set(err, CS_ERR_INVALID, "design: expected an object");
    json_t *v;
    const char *key;
    double *const slots[] = {&fd->young, &fd->poisson, &fd->density, &fd->width, &fd->thickness};
    static const char *const names[] = {"young", "poisson", "density", "width", "thickness"};
    static const double units[] = {1e9, 1, 1, 1e-3, 1e-3}; /* GPa, -, kg/m³, mm, mm */
    json_object_foreach(mat, key, v) {
        size_t i = 0;
        while (i < 5 && strcmp(key, names[i]) != 0) ++i;
        if (i == 5 && strcmp(key, "edges_per_segment") != 0 && strcmp(key, "deploy_steps") != 0)
            return cs_error_set(err, CS_ERR_INVALID, "design.%s: not a member (young, poisson, density, width, thickness, "
                                "edges_per_segment, deploy_steps)", key);
        if (i < 5 && !(json_is_number(v) && json_number_value(v) > 0))
            return cs_error_set(err, CS_ERR_INVALID, "design.%s: expected a positive number", key);
        if (i < 5) *slots[i] = json_number_value(v) * units[i];
    }
    if (!member_int(mat, "edges_per_segment", 5, 10000, fd->edges_per_segment, &edges) ||
        !member_int(mat, "deploy_steps", 1, 100000, 20, &steps))
        return cs_error_set(err, CS_ERR_INVALID, "design: edges_per_segment in [5, 10000], deploy_steps in [1, 100000]");
    fd->plan.rows = rows, fd->plan.cols = cols, fd->opt.max_iterations = iterations;
    fd->control_points = k, fd->edges_per_segment = edges;
    w->E = fd->young, w->nu = fd->poisson, w->density = fd->density, w->width = fd->width, w->height = fd->thickness;
    w->control_points = k, w->edges_per_segment = edges, w->deploy_steps = (int)steps;
    return CS_OK;
}

/* Check a flattening's request (the surface and the options): f ready to solve, else the error. */
static cs_status flat_setup(flat_job *f, json_t *root, const char *iterations_key, cs_error *err)
{
    f->fd = cs_flatten_def_default(); /* `cshell flatten`'s defaults: GFRP 26 GPa, 10 x 1.5 mm */
    f->w = cs_design_write_def_default();
    cs_status st = flat_options(root, iterations_key, f, err);
    if (st == CS_OK) st = flat_surface(f, json_object_get(root, "surface"), err);
    f->fd.name = f->mesh ? "surface.obj" : "surface.surface";
    f->fd.on_iteration = on_plan_iteration, f->fd.iteration_ctx = f;
    return st;
}

/* The planarization (cs_flatten, its iterations reported as f->stage) and its layout as a design
 * file's text (deployed to the mean opening angle on the surface), or NULL (cancelled, or err set). */
static char *flat_solve(flat_job *f, cs_error *err)
{
    job_ctx *c = f->c;
    c->max_iterations = f->fd.opt.max_iterations;
    if (!stage(c, f->stage)) return NULL;
    f->solved = true;
    if (cs_flatten(f->surface, &f->fd, &f->res, err) != CS_OK || c->stopped) return NULL;
    if (f->res.rep.status == CS_OPT_ERROR) {
        cs_error_set(err, CS_ERR_NUMERIC, "the planarization failed: %s", f->res.rep.message);
        return NULL;
    }
    cs_design_write_def w = f->w;
    w.name = "flattened", w.description = "cshell studio: the flat layout of a surface (inverse design)";
    w.nnodes = f->res.layout.nnodes, w.xy = f->res.layout.xy, w.ncurves = f->res.layout.ncurves;
    w.curves = f->res.layout.curves, w.deploy_angle_deg = f->res.m1.deployed_angle_mean / CS_DEG;
    return cs_design_file_format_text(&w, err);
}

/* What the planarization achieved (docs/studio.md "Inverse design"). */
static json_t *flat_result(const flat_job *f)
{
    const cs_flatten_result *fr = &f->res;
    json_t *o = json_object();
    json_object_set_new(o, "outcome", json_string(cs_opt_status_name(fr->rep.status)));
    json_object_set_new(o, "message", json_string(fr->rep.message));
    json_object_set_new(o, "iterations", json_integer(fr->rep.iterations));
    json_object_set_new(o, "objective", json_pack("{soso}", "start", csi_studio_num(fr->t0.total), "end", csi_studio_num(fr->t1.total)));
    json_object_set_new(o, "terms", json_pack("{sosososo}", "len", csi_studio_num(fr->t1.len), "alpha", csi_studio_num(fr->t1.alpha),
                                              "eq", csi_studio_num(fr->t1.eq), "bnd", csi_studio_num(fr->t1.bnd)));
    json_object_set_new(o, "length_deviation_max", csi_studio_num(fr->m1.length_dev_max));
    json_object_set_new(o, "length_deviation_mean", csi_studio_num(fr->m1.length_dev_mean));
    json_object_set_new(o, "flat_angle_min_deg", csi_studio_num(fr->m1.flat_angle_min / CS_DEG));
    json_object_set_new(o, "flat_angle_max_deg", csi_studio_num(fr->m1.flat_angle_max / CS_DEG));
    json_object_set_new(o, "angle_deg", csi_studio_num(fr->m1.deployed_angle_mean / CS_DEG));
    json_object_set_new(o, "reachable", json_boolean(fr->verdict[0] == '\0'));
    json_object_set_new(o, "verdict", json_string(fr->verdict));
    return o;
}

/* The error reply of a failed flattening. */
static void flat_failed(cs_studio_reply *r, const cs_error *err, int64_t id)
{
    cs_studio_reply_error(r, err->status == CS_ERR_NOMEM ? 500 : err->status == CS_ERR_INVALID ? 400 : 422,
                          cs_status_name(err->status ? err->status : CS_NOT_CONVERGED), id, "flatten: %s", err->message);
}

static void job_flatten(cs_studio_session *s, json_t *root, int64_t id, job_ctx *c, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    flat_job f = {.c = c, .stage = "planarize"};
    if (flat_setup(&f, root, "max_iterations", &err) != CS_OK) {
        csi_studio_reply_status(r, &err, id);
        flat_job_free(&f);
        return;
    }
    if (c->h && c->h->accepted) c->h->accepted(c->h->ctx, c->kind);
    char *text = flat_solve(&f, &err);
    cs_status st = text ? csi_studio_set_current(s, text, "flattened design", true, &err) : err.status;
    if (c->stopped) {
        cancelled(c, id, r);
    } else if (st == CS_OK) {
        json_t *o = flat_result(&f);
        json_object_set_new(o, "kind", json_string("flatten"));
        if (id >= 0) json_object_set_new(o, "id", json_integer(id));
        json_object_set_new(o, "summary", csi_studio_design_summary(s));
        csi_studio_reply_json(r, o);
    } else {
        flat_failed(r, &err, id);
    }
    flat_job_free(&f);
}

/* `cshell inverse` as one job: the planarization (stage "flatten"), then, when the surface is
 * reachable (cs_flatten's verdict), the design optimization of the layout towards the same surface
 * (stage "optimize"): its own mesh for an OBJ surface (the chart), else the patch sampled on a
 * target_cells × target_cells uv grid (docs/inverse.md "The target"). The session changes only
 * when both succeed: the optimized design becomes the base design, as after an optimization. */
static void job_inverse(cs_studio_session *s, json_t *root, int64_t id, job_ctx *c, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    flat_job f = {.c = c, .stage = "flatten"};
    opt_job o = {.c = c, .alpha = NAN};
    opt_options op;
    int64_t cells = 0;
    cs_status st = flat_setup(&f, root, "flatten_max_iterations", &err);
    if (st == CS_OK) st = opt_parse(root, "max_iterations", &op, &err);
    if (st == CS_OK && !member_int(root, "target_cells", 2, 1024, 64, &cells))
        st = cs_error_set(&err, CS_ERR_INVALID, "target_cells: expected an integer in [2, 1024]");
    if (st != CS_OK) {
        csi_studio_reply_status(r, &err, id);
        flat_job_free(&f);
        return;
    }
    if (c->h && c->h->accepted) c->h->accepted(c->h->ctx, c->kind);
    char *text = flat_solve(&f, &err);
    cs_design_file *design = NULL;
    st = text ? CS_OK : err.status ? err.status : CS_NOT_CONVERGED;
    if (st == CS_OK && f.res.verdict[0])
        st = cs_error_set(&err, CS_NOT_CONVERGED, "not reachable with the %lld x %lld grid of topology %s: %s; design "
                          "optimization not run", (long long)f.fd.plan.rows, (long long)f.fd.plan.cols,
                          cs_plan_topology_name(f.fd.plan.topology), f.res.verdict);
    if (st == CS_OK && !(design = cs_design_file_parse(text, "flattened design", &err))) st = err.status;
    if (st == CS_OK && (!(o.lfile = cs_design_file_linkage(design, &err)) || !(o.lk = cs_linkage_file_create(o.lfile, &err))))
        st = err.status;
    if (st == CS_OK) {
        o.design = design, o.file = o.lfile, o.njoints = cs_linkage_njoints(o.lk);
        cs_trimesh *mesh = f.mesh ? f.mesh : cs_surface_mesh(f.surface, cells, cells, &err);
        f.mesh = NULL; /* o owns it */
        st = mesh ? opt_prepare(&o, &op, NULL, mesh, &err) : err.status;
    }
    cs_free(text);
    if (c->stopped) {
        cancelled(c, id, r);
    } else if (st != CS_OK) {
        flat_failed(r, &err, id);
    } else {
        /* the optimization's result, with what the planarization achieved */
        opt_run(&o, s, &op, json_pack("{ssso}", "kind", "inverse", "flatten", flat_result(&f)), id, r);
    }
    opt_job_free(&o);
    cs_design_file_destroy(&design);
    flat_job_free(&f);
}

/* ---------------------------------------------------------------------------------- */
/* Analysis */

typedef struct ana_job {
    cs_loads_file *loads;
    cs_linkage_support *supports;
    int64_t nsupports;
    bool *fixed;
    double *q0, *ghost, *vm, *util, *disp, *q;
    int64_t nmodes;
    bool ramp;          /* a load ramp after the modes (as `cshell analyze --ramp`) */
    double ramp_max;    /* its largest load factor, NAN = the library's default */
} ana_job;

static void ana_job_free(ana_job *a)
{
    cs_loads_file_destroy(&a->loads);
    cs_free(a->supports), cs_free(a->fixed), cs_free(a->q0), cs_free(a->ghost), cs_free(a->vm), cs_free(a->util);
    cs_free(a->disp), cs_free(a->q);
}

/* Rod vertex positions of lk's accepted state, segment by segment (3 per vertex). */
static void vertex_positions(const cs_linkage *lk, double *out)
{
    for (int64_t seg = 0, v = 0; seg < cs_linkage_nsegments(lk); ++seg) {
        int64_t n = cs_rod_nvertices(cs_linkage_segment_rod(lk, seg));
        memcpy(out + 3 * v, cs_linkage_segment_state(lk, seg), sizeof(double) * (size_t)(3 * n));
        v += n;
    }
}

/* The loads (body.loads, default self-weight), their supports (the linkage's pin clamped when the
 * file gives none, as `cshell analyze`) and the fixed mask. */
static cs_status ana_setup(ana_job *a, const cs_studio_session *s, json_t *root, cs_error *err)
{
    json_t *l = json_object_get(root, "loads");
    char *text = l ? file_text(l) : cs_strdup("{\"format\": \"" CS_LOADS_FORMAT "\", \"self_weight\": {}}");
    if (!text) return cs_error_set(err, CS_ERR_INVALID, "loads: expected a cshell.loads/1 file (object or text)");
    a->loads = cs_loads_file_parse(text, "loads", err);
    cs_free(text);
    if (!a->loads || cs_loads_file_check(a->loads, s->lk, err) != CS_OK) return err->status;
    int64_t n = 0, nj = cs_linkage_njoints(s->lk), nvars = cs_linkage_nvars(s->lk);
    const cs_linkage_support *sup = cs_loads_file_supports(a->loads, &n);
    a->supports = cs_calloc((size_t)(n > 0 ? n : 1), sizeof *a->supports);
    a->fixed = cs_malloc(sizeof(bool) * (size_t)nvars);
    if (!a->supports || !a->fixed) return cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    if (n > 0) memcpy(a->supports, sup, sizeof *sup * (size_t)n), a->nsupports = n;
    for (int64_t j = 0; n == 0 && a->nsupports == 0 && j < nj; ++j)
        if (cs_linkage_fixed(s->lk)[cs_linkage_joint_var(s->lk, j) + CS_LINKAGE_P])
            a->supports[a->nsupports++] = (cs_linkage_support){j, CS_SUPPORT_FIXED, {0, 0, 0}};
    if (a->nsupports == 0) return cs_error_set(err, CS_ERR_INVALID, "loads: supports: none given and the linkage pins no joint");
    return cs_linkage_support_mask(s->lk, a->nsupports, a->supports, cs_loads_file_hold(a->loads), a->fixed, err);
}

/* The loaded equilibrium from the deployed state (lk holds it, the loads set): iterations, stability. */
static cs_status ana_solve(ana_job *a, cs_linkage *lk, job_ctx *c, cs_newton_report *rep, cs_error *err)
{
    cs_model m = cs_linkage_model(lk);
    cs_newton_def d = cs_newton_def_default();
    d.max_iter = 200, d.energy_tol = 0; /* converged on the forces, as `cshell analyze` */
    d.cancel = job_cancelled, d.cancel_ctx = c;
    cs_newton *nt = cs_newton_create(&m, a->fixed, &d, err);
    if (!nt) return err->status;
    memcpy(a->q, cs_linkage_state(lk), sizeof(double) * (size_t)cs_linkage_nvars(lk));
    cs_status st = cs_newton_solve(nt, a->q, rep, err);
    cs_newton_destroy(&nt);
    return st;
}

/* The K lowest vibration modes of the loaded state (lumped mass, the supports' mask): frequency and,
 * per rod vertex, its motion when the mode's largest position entry moves a tenth of the joints'
 * extent (the scale of `cshell analyze`'s mode pictures). */
static json_t *ana_modes(ana_job *a, const cs_studio_session *s, job_ctx *c, cs_error *err)
{
    cs_linkage *lk = s->lk;
    int64_t n = cs_linkage_nvars(lk), K = a->nmodes, nv = cs_linkage_von_mises_count(lk);
    double *vals = cs_calloc((size_t)K, sizeof(double)), *vecs = cs_malloc(sizeof(double) * (size_t)(n * K));
    double *base = cs_malloc(sizeof(double) * (size_t)(3 * nv)), *moved = cs_malloc(sizeof(double) * (size_t)(3 * nv));
    cs_linkage_snapshot *snap = cs_linkage_snapshot_create(lk, err);
    cs_status st = vals && vecs && base && moved && snap ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    cs_linkage_modes_def md = cs_linkage_modes_def_default();
    md.metric = CS_MODES_MASS, md.fixed = a->fixed;
    md.eigen.cancel = job_cancelled, md.eigen.cancel_ctx = c;
    cs_eigen_report er;
    if (st == CS_OK) st = cs_linkage_lowest_modes(lk, &md, (int)K, vals, vecs, &er, err);
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int k = 0; k < 3; ++k) {
            double x = cs_linkage_state(lk)[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + k];
            lo[k] = fmin(lo[k], x), hi[k] = fmax(hi[k], x);
        }
    double extent = fmax(fmax(hi[0] - lo[0], hi[1] - lo[1]), hi[2] - lo[2]);
    json_t *modes = json_array();
    if (st == CS_OK) vertex_positions(lk, base);
    for (int64_t k = 0; st == CS_OK && k < K && stage(c, "modes"); ++k) {
        const double *v = vecs + k * n;
        double vmax = 0;
        for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
            for (int i = 0; i < 3; ++i) vmax = fmax(vmax, fabs(v[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + i]));
        double amp = vmax > 0 ? 0.1 * extent / vmax : 0;
        for (int64_t i = 0; i < n; ++i) a->q[i] = cs_linkage_state(lk)[i] + amp * v[i];
        st = cs_linkage_set_state(lk, a->q, err);
        if (st == CS_OK) vertex_positions(lk, moved);
        cs_linkage_snapshot_restore(snap, lk);
        json_t *rods = json_array();
        for (int64_t seg = 0, o = 0; st == CS_OK && seg < cs_linkage_nsegments(lk); ++seg) {
            int64_t m = 3 * cs_rod_nvertices(cs_linkage_segment_rod(lk, seg));
            json_t *r = json_array();
            for (int64_t i = 0; i < m; ++i) json_array_append_new(r, csi_studio_num(moved[o + i] - base[o + i]));
            json_array_append_new(rods, r);
            o += m;
        }
        json_array_append_new(modes, json_pack("{sososo}", "hz", csi_studio_num(sqrt(fmax(vals[k], 0)) / (2 * CS_PI)),
                                               "eigenvalue", csi_studio_num(vals[k]), "motion", rods));
    }
    if (snap) cs_linkage_snapshot_restore(snap, lk);
    cs_linkage_snapshot_destroy(&snap);
    cs_free(vals), cs_free(vecs), cs_free(base), cs_free(moved);
    if (st != CS_OK || c->stopped) json_decref(modes), modes = NULL;
    return modes;
}

/* The load ramp of `cshell analyze --ramp` from the deployed state (load factor 0 up, the supports'
 * mask, the smallest yield stress of the segments as the stress limit when they give one): how it
 * ended and its factors, or NULL (err set, or cancelled). */
static json_t *ana_ramp(ana_job *a, const cs_studio_session *s, job_ctx *c, cs_error *err)
{
    cs_linkage *lk = s->lk;
    cs_linkage_snapshot_restore(s->cache[s->last].snap, lk);
    if (cs_linkage_set_load_factor(lk, 0.0, err) != CS_OK) return NULL;
    cs_load_ramp_def d = cs_load_ramp_def_default();
    d.fixed = a->fixed;
    if (!isnan(a->ramp_max)) d.lambda_max = a->ramp_max;
    const double *yield = cs_linkage_file_yield_stress(s->file);
    double ymin = 0;
    for (int64_t k = 0; yield && k < cs_linkage_nsegments(lk); ++k)
        if (yield[k] > 0 && (ymin == 0 || yield[k] < ymin)) ymin = yield[k];
    d.materials = cs_linkage_file_stress(s->file), d.stress_limit = ymin;
    d.newton.cancel = job_cancelled, d.newton.cancel_ctx = c;
    cs_load_ramp_report rr;
    if (cs_linkage_load_ramp(lk, &d, NULL, &rr, err) != CS_OK) return NULL;
    static const char *const ends[] = {"critical", "stress", "lambda_max", "steps"};
    return json_pack("{sssososososIsI}", "end", ends[rr.end], "lambda_critical", csi_studio_num(rr.lambda_critical),
                     "lambda_stable", csi_studio_num(rr.lambda_stable), "lowest_eigenvalue",
                     csi_studio_num(rr.lowest_eigenvalue), "max_stress", csi_studio_num(rr.max_stress), "steps",
                     (json_int_t)rr.steps, "newton_iterations", (json_int_t)rr.newton_iterations);
}

/* The analysis on the session's linkage at its last deployed state, which it holds again after. */
static json_t *ana_run(ana_job *a, cs_studio_session *s, job_ctx *c, int64_t id, cs_error *err)
{
    cs_linkage *lk = s->lk;
    int64_t n = cs_linkage_nvars(lk), nv = cs_linkage_von_mises_count(lk);
    cs_linkage_snapshot_restore(s->cache[s->last].snap, lk);
    a->q0 = cs_malloc(sizeof(double) * (size_t)n), a->q = cs_malloc(sizeof(double) * (size_t)n);
    a->ghost = cs_malloc(sizeof(double) * (size_t)(3 * nv));
    a->disp = cs_malloc(sizeof(double) * (size_t)(3 * nv)), a->vm = cs_malloc(sizeof(double) * (size_t)nv);
    a->util = cs_malloc(sizeof(double) * (size_t)nv);
    if (!a->q0 || !a->q || !a->ghost || !a->disp || !a->vm || !a->util) {
        cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
        return NULL;
    }
    memcpy(a->q0, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    vertex_positions(lk, a->ghost);
    cs_linkage_loads L = *cs_loads_file_loads(a->loads);
    cs_status st = cs_loads_file_hold(a->loads) == CS_HOLD_TORQUE ? cs_linkage_torque(lk, a->q0, &L.hold_torque, err) : CS_OK;
    if (st == CS_OK) st = cs_linkage_set_loads(lk, &L, err);
    cs_newton_report rep;
    memset(&rep, 0, sizeof rep);
    if (st == CS_OK && stage(c, "equilibrium")) st = ana_solve(a, lk, c, &rep, err);
    json_t *out = NULL, *modes = NULL;
    double vmax = NAN, dmax = 0, umax = NAN;
    if (st == CS_OK && !c->stopped) {
        vertex_positions(lk, a->disp);
        for (int64_t v = 0; v < nv; ++v) {
            const double *x = a->disp + 3 * v, *g = a->ghost + 3 * v;
            a->disp[v] = hypot(hypot(x[0] - g[0], x[1] - g[1]), x[2] - g[2]); /* in place: v <= 3 v */
            dmax = fmax(dmax, a->disp[v]);
        }
        st = cs_linkage_von_mises(lk, cs_linkage_state(lk), cs_linkage_file_stress(s->file), a->vm, &vmax, err);
        if (st == CS_OK) umax = cs_linkage_utilization(lk, a->vm, cs_linkage_file_yield_stress(s->file), NULL, a->util);
    }
    if (st == CS_OK && !c->stopped && a->nmodes > 0 && stage(c, "modes")) {
        modes = ana_modes(a, s, c, err);
        st = modes || c->stopped ? CS_OK : err->status;
    }
    if (st == CS_OK && !c->stopped) {
        out = csi_studio_state_geometry(lk, a->vm);
        json_t *rods = json_object_get(out, "rods");
        csi_studio_rod_field(rods, lk, "displacement", a->disp);
        if (isfinite(umax)) csi_studio_rod_field(rods, lk, "utilization", a->util);
        json_object_set_new(out, "kind", json_string("analyze"));
        if (id >= 0) json_object_set_new(out, "id", json_integer(id));
        json_object_set_new(out, "field", json_string("displacement"));
        json_object_set_new(out, "iterations", json_integer(rep.iterations));
        json_object_set_new(out, "stable", json_boolean(rep.stable));
        json_object_set_new(out, "energy", csi_studio_num(cs_linkage_energy(lk, cs_linkage_state(lk), NULL)));
        json_object_set_new(out, "max_displacement", csi_studio_num(dmax));
        json_object_set_new(out, "max_von_mises", csi_studio_num(vmax));
        json_object_set_new(out, "max_utilization", csi_studio_num(umax));
        json_object_set_new(out, "angle_deg", csi_studio_num(s->cache[s->last].alpha / CS_DEG));
        json_object_set_new(out, "modes", modes ? modes : json_array());
        modes = NULL;
    }
    if (st == CS_OK && !c->stopped && a->ramp && stage(c, "ramp")) {
        json_t *ramp = ana_ramp(a, s, c, err);
        st = ramp || c->stopped ? CS_OK : err->status;
        json_object_set_new(out, "ramp", ramp ? ramp : json_null());
    }
    json_decref(modes);
    cs_error e2;
    cs_linkage_set_loads(lk, NULL, &e2); /* the session's linkage as it was */
    cs_linkage_snapshot_restore(s->cache[s->last].snap, lk);
    if (st != CS_OK && out) json_decref(out), out = NULL;
    return out;
}

static void job_analyze(cs_studio_session *s, json_t *root, int64_t id, job_ctx *c, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    ana_job a;
    memset(&a, 0, sizeof a);
    cs_status st = CS_OK;
    if (!(s->deployed && s->last > 0))
        st = cs_error_set(&err, CS_ERR_INVALID, "analyze: nothing deployed yet (POST /api/deploy first)");
    else if (!member_int(root, "modes", 0, JOB_MAX_MODES, 0, &a.nmodes))
        st = cs_error_set(&err, CS_ERR_INVALID, "modes: expected an integer in [0, %d]", JOB_MAX_MODES);
    json_t *ramp = json_object_get(root, "ramp"), *rmax = json_object_get(root, "ramp_max");
    a.ramp = json_is_true(ramp), a.ramp_max = NAN;
    if (st == CS_OK && ramp && !json_is_boolean(ramp))
        st = cs_error_set(&err, CS_ERR_INVALID, "ramp: expected true or false");
    else if (st == CS_OK && rmax && !(json_is_number(rmax) && (a.ramp_max = json_number_value(rmax)) > 0 && isfinite(a.ramp_max)))
        st = cs_error_set(&err, CS_ERR_INVALID, "ramp_max: expected a positive number");
    if (st == CS_OK) st = ana_setup(&a, s, root, &err);
    if (st != CS_OK) {
        csi_studio_reply_status(r, &err, id);
        ana_job_free(&a);
        return;
    }
    if (c->h && c->h->accepted) c->h->accepted(c->h->ctx, c->kind);
    json_t *out = ana_run(&a, s, c, id, &err);
    if (c->stopped) json_decref(out), out = NULL, cancelled(c, id, r);
    else if (out) csi_studio_reply_json(r, out);
    else cs_studio_reply_error(r, err.status == CS_ERR_NOMEM ? 500 : 422, cs_status_name(err.status), id, "analyze: %s",
                               err.message);
    ana_job_free(&a);
}

void cs_studio_job(cs_studio_session *s, const char *body, int64_t id, const cs_studio_job_hooks *hooks,
                   cs_studio_reply *r)
{
    json_t *root = csi_studio_request_object(body, id, r);
    if (!root) return;
    const char *kind = json_string_value(json_object_get(root, "kind"));
    job_ctx c = {.h = hooks, .kind = kind, .t0 = cs_clock_seconds()};
    if (!s->lk && !(kind && (strcmp(kind, "flatten") == 0 || strcmp(kind, "inverse") == 0))) cs_studio_reply_error(r, 404, "invalid", id, "no design loaded");
    else if (kind && strcmp(kind, "optimize") == 0) job_optimize(s, root, id, &c, r);
    else if (kind && strcmp(kind, "analyze") == 0) job_analyze(s, root, id, &c, r);
    else if (kind && strcmp(kind, "flatten") == 0) job_flatten(s, root, id, &c, r);
    else if (kind && strcmp(kind, "inverse") == 0) job_inverse(s, root, id, &c, r);
    else cs_studio_reply_error(r, 400, "invalid", id, "kind: expected \"optimize\", \"flatten\", \"inverse\" or \"analyze\"");
    json_decref(root);
}
