/* Deployment benchmarks: linkages of growing size and the real X-shell linkages of the
 * ElasticRods project (tests/data/elasticrods, MIT licence), deployed from flat in 40
 * continuation steps. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"

/* Edge properties of a rectangular section w x h of Young's modulus E, ν = 0.3. */
static cs_rod_edge_props section_props(double E, double w, double h, cs_section **section)
{
    cs_section_def sd = cs_section_def_default();
    sd.kind = CS_SECTION_RECTANGLE, sd.width = w, sd.height = h;
    *section = cs_section_create(&sd, NULL);
    const cs_section_props *sp = cs_section_properties(*section);
    double G = E / (2 * 1.3);
    return (cs_rod_edge_props){E * sp->area, {E * sp->I_uu, E * sp->I_uv, E * sp->I_vv}, G * sp->J, 0};
}

/* Joint nearest to the centroid of the joints: pinned to remove rigid motion. */
static int64_t central_joint(const cs_linkage_def *d)
{
    double c[2] = {0, 0};
    for (int64_t j = 0; j < d->njoints; ++j) c[0] += d->joint_positions[3 * j], c[1] += d->joint_positions[3 * j + 1];
    c[0] /= (double)d->njoints, c[1] /= (double)d->njoints;
    int64_t best = 0;
    double bd = INFINITY;
    for (int64_t j = 0; j < d->njoints; ++j) {
        double dx = d->joint_positions[3 * j] - c[0], dy = d->joint_positions[3 * j + 1] - c[1];
        if (dx * dx + dy * dy < bd) bd = dx * dx + dy * dy, best = j;
    }
    return best;
}

/* Deploy lk (average-angle mode) from its state to the target average angle; fills one
 * benchmark result. */
/* CS_BENCH_INTERP_ERROR: the output states of a deployment (rod vertices, energies) and, at
 * interpolated ones, |g_f| relative to the step's scale |g_f(ᾱ + Δ) − g_f(ᾱ)| (the gradient the
 * output spacing Δ would cause if x stayed; cshell/deploy.h), to compare with exact outputs. */
typedef struct output_log {
    cs_linkage *lk;
    int64_t nv3;      /* vertex coordinates per state */
    double delta;     /* output spacing (rad) */
    double *verts, *energy, *gratio, *g, *g2, *q;
    bool *interp;
} output_log;

static bool log_output(void *ctx, int k, int nsteps, const cs_deploy_step *rec)
{
    (void)nsteps;
    output_log *o = ctx;
    int64_t at = (int64_t)k * o->nv3, n = cs_linkage_nvars(o->lk), ib = cs_linkage_average_angle_index(o->lk);
    for (int64_t sg = 0; sg < cs_linkage_nsegments(o->lk); ++sg) {
        int64_t m = 3 * cs_rod_nvertices(cs_linkage_segment_rod(o->lk, sg));
        memcpy(o->verts + at, cs_linkage_segment_state(o->lk, sg), sizeof(double) * (size_t)m);
        at += m;
    }
    o->energy[k] = rec->energy, o->interp[k] = rec->interpolated, o->gratio[k] = NAN;
    if (rec->interpolated) {
        const bool *fixed = cs_linkage_fixed(o->lk);
        memcpy(o->q, cs_linkage_state(o->lk), sizeof(double) * (size_t)n);
        cs_error e;
        if (cs_linkage_gradient(o->lk, o->q, o->g, &e) != CS_OK) return true;
        o->q[ib] += o->delta;
        if (cs_linkage_gradient(o->lk, o->q, o->g2, &e) != CS_OK) return true;
        double gg = 0, ss = 0;
        for (int64_t i = 0; i < n; ++i)
            if (!fixed[i]) gg += o->g[i] * o->g[i], ss += (o->g2[i] - o->g[i]) * (o->g2[i] - o->g[i]);
        o->gratio[k] = sqrt(gg / ss);
    }
    return true;
}

static void output_log_init(output_log *o, cs_linkage *lk, int K, double delta)
{
    int64_t n = cs_linkage_nvars(lk);
    o->lk = lk, o->delta = delta, o->nv3 = 0;
    for (int64_t sg = 0; sg < cs_linkage_nsegments(lk); ++sg) o->nv3 += 3 * cs_rod_nvertices(cs_linkage_segment_rod(lk, sg));
    o->verts = cs_malloc(sizeof(double) * (size_t)(o->nv3 * K));
    o->energy = cs_malloc(sizeof(double) * (size_t)K), o->gratio = cs_malloc(sizeof(double) * (size_t)K);
    o->g = cs_malloc(sizeof(double) * (size_t)n), o->g2 = cs_malloc(sizeof(double) * (size_t)n);
    o->q = cs_malloc(sizeof(double) * (size_t)n);
    o->interp = cs_malloc(sizeof(bool) * (size_t)K);
}

static void output_log_free(output_log *o)
{
    cs_free(o->verts), cs_free(o->energy), cs_free(o->gratio), cs_free(o->g), cs_free(o->g2), cs_free(o->q);
    cs_free(o->interp);
}

/* The interpolated outputs of x against the exact ones of e: max vertex deviation relative to the
 * vertices' bounding-box diagonal, max relative energy error, max |g_f| ratio. */
static void output_log_compare(const output_log *x, const output_log *e, int K)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t i = 0; i < e->nv3; ++i) lo[i % 3] = fmin(lo[i % 3], e->verts[i]), hi[i % 3] = fmax(hi[i % 3], e->verts[i]);
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    double dv = 0, de = 0, dg = 0;
    int ni = 0;
    for (int k = 0; k < K; ++k) {
        if (!x->interp[k]) continue;
        ++ni;
        double m = 0;
        for (int64_t i = 0; i < 3 * (e->nv3 / 3); i += 3) {
            const double *a = x->verts + (int64_t)k * x->nv3 + i, *b = e->verts + (int64_t)k * e->nv3 + i;
            m = fmax(m, sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2])));
        }
        dv = fmax(dv, m / diag), de = fmax(de, fabs(x->energy[k] - e->energy[k]) / fabs(e->energy[k]));
        dg = fmax(dg, x->gratio[k]);
        fprintf(stderr, "interp %2d  vertex %.3e  energy %.3e  |g_f| / scale %.3e\n", k, m / diag,
                fabs(x->energy[k] - e->energy[k]) / fabs(e->energy[k]), x->gratio[k]);
    }
    fprintf(stderr, "interpolated outputs %d/%d: max vertex deviation %.3e of the diagonal, max energy error %.3e, "
            "max |g_f| / scale %.3e\n", ni, K, dv, de, dg);
}

static bench_result deploy_linkage(cs_linkage *lk, double target, double bump, bool relative)
{
    bench_result r;
    memset(&r, 0, sizeof r);
    cs_error err;
    r.nvars = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)r.nvars);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)r.nvars);
    cs_deploy_def dd = cs_deploy_def_default();
    dd.target_angle = target;
    dd.perturbation = bump;
    dd.perturbation_relative = relative;
    /* CS_STEPS overrides the 40 continuation steps (1 to 400) */
    enum { MAX_STEPS = 400 };
    if (getenv("CS_STEPS")) dd.steps = atoi(getenv("CS_STEPS"));
    if (dd.steps < 1 || dd.steps > MAX_STEPS) dd.steps = 40;
    cs_deploy_step steps[MAX_STEPS];
    /* CS_BENCH_THREADS=n: the linkage's assembly on n threads (cs_linkage_set_threads) */
    if (getenv("CS_BENCH_THREADS") && cs_linkage_set_threads(lk, atoi(getenv("CS_BENCH_THREADS")), &err) != CS_OK)
        fprintf(stderr, "bench: %s\n", err.message);
    dd.newton.verbose = getenv("CS_BENCH_VERBOSE") != NULL;
    if (getenv("CS_GTOL")) dd.newton.gtol_rel = atof(getenv("CS_GTOL"));
    if (getenv("CS_CURVATURE")) dd.curvature_weight = atof(getenv("CS_CURVATURE"));
    if (getenv("CS_BUMP")) dd.perturbation = atof(getenv("CS_BUMP"));
    if (getenv("CS_EXPANSIONS")) dd.newton.max_expansions = atoi(getenv("CS_EXPANSIONS"));
    if (getenv("CS_BUMP_REL")) dd.perturbation_relative = atoi(getenv("CS_BUMP_REL")) != 0;
    /* CS_BRANCH=bump: the hand-set bump instead of eigen branching (the bump's sign forces the side there) */
    if (getenv("CS_BRANCH") && strcmp(getenv("CS_BRANCH"), "bump") == 0) dd.branching = CS_DEPLOY_BRANCH_BUMP;
    /* CS_STEPPING=adaptive: solver steps of their own length between the output states */
    if (getenv("CS_STEPPING") && strcmp(getenv("CS_STEPPING"), "adaptive") == 0) dd.stepping = CS_DEPLOY_STEP_ADAPTIVE;
    /* CS_OUTPUTS=exact: adaptive solver steps land on every output angle (not interpolated there) */
    if (getenv("CS_OUTPUTS") && strcmp(getenv("CS_OUTPUTS"), "exact") == 0) dd.outputs = CS_DEPLOY_OUTPUT_EXACT;
    output_log lx, le;
    bool compare = getenv("CS_BENCH_INTERP_ERROR") != NULL;
    if (compare) {
        double a0 = q[cs_linkage_average_angle_index(lk)];
        output_log_init(&lx, lk, dd.steps, (target - a0) / dd.steps), output_log_init(&le, lk, dd.steps, (target - a0) / dd.steps);
        cs_linkage_snapshot *snap = cs_linkage_snapshot_create(lk, &err);
        double *q0 = cs_malloc(sizeof(double) * (size_t)r.nvars);
        memcpy(q0, q, sizeof(double) * (size_t)r.nvars);
        cs_deploy_def de = dd;
        de.outputs = CS_DEPLOY_OUTPUT_EXACT, de.progress = log_output, de.progress_ctx = &le;
        cs_linkage_deploy(lk, q, &de, steps, &err);
        cs_linkage_snapshot_restore(snap, lk);
        memcpy(q, q0, sizeof(double) * (size_t)r.nvars);
        cs_linkage_snapshot_destroy(&snap);
        cs_free(q0);
        dd.progress = log_output, dd.progress_ctx = &lx;
    }
    r.status = cs_linkage_deploy(lk, q, &dd, steps, &err);
    if (compare) {
        output_log_compare(&lx, &le, dd.steps);
        output_log_free(&lx), output_log_free(&le);
    }
    if (r.status != CS_OK) fprintf(stderr, "bench: deployment: %s\n", err.message);
    /* CS_BENCH_STEPS: the per-step records alone (where a deployment's iterations go) */
    if (getenv("CS_BENCH_VERBOSE") || getenv("CS_BENCH_STEPS"))
        for (int k = 0; k < dd.steps; ++k)
            fprintf(stderr, "step %2d  alpha %.4f  E %.10g  torque %.10g  it %d  substeps %d  retries %d  stable %d  "
                    "limit %d (%.6g J)  fac %lld  branch %d  interpolated %d  %s\n", k, steps[k].alpha_bar,
                    steps[k].energy, steps[k].torque, steps[k].iterations, steps[k].substeps, steps[k].retries,
                    steps[k].stable, steps[k].limit_point, steps[k].energy_released,
                    (long long)steps[k].factorizations, steps[k].branch, steps[k].interpolated,
                    cs_status_name(steps[k].status));
    for (int k = 0; k < dd.steps; ++k) {
        r.total += steps[k].seconds;
        r.factor += steps[k].seconds_factor;
        r.assembly += steps[k].seconds_assembly;
        r.iterations += steps[k].iterations;
        r.factorizations += steps[k].factorizations;
    }
    cs_free(q);
    return r;
}

/* Deploy a linkage definition (average angle, the central joint pinned). */
static bench_result deploy(cs_linkage_def def, double target, double bump, bool relative, int64_t *njoints)
{
    bench_result r;
    memset(&r, 0, sizeof r);
    def.average_angle = true;
    def.pin_joint = central_joint(&def);
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) {
        fprintf(stderr, "bench: %s\n", err.message);
        r.status = err.status;
        return r;
    }
    *njoints = cs_linkage_njoints(lk);
    r = deploy_linkage(lk, target, bump, relative);
    cs_linkage_destroy(&lk);
    return r;
}

/* A C-shell design file (its flat linkage, pinned and actuated as the file says), deployed to the
 * file's target angle from above (bump 1e-3 of the joints' extent, as `cshell deploy --up`). */
static bench_result design_scene(const char *path, int64_t *njoints)
{
    bench_result r;
    memset(&r, 0, sizeof r);
    cs_error err;
    cs_linkage_file *f = cs_design_or_linkage_load(path, &err);
    cs_linkage *lk = f ? cs_linkage_file_create(f, &err) : NULL;
    if (!lk) {
        fprintf(stderr, "bench: %s: %s\n", path, err.message);
        r.status = err.status;
    } else {
        *njoints = cs_linkage_njoints(lk);
        r = deploy_linkage(lk, cs_linkage_file_deployment(f).angle, 1e-3, true);
    }
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
    return r;
}

/* A regular n x n net of straight rods at ±45° whose spacing grows smoothly across the net:
 * its quadrilaterals are not rhombi, so it cannot stay flat and buckles like an X-shell. */
static bench_result graded_grid(int64_t n, int64_t *njoints)
{
    double *pos = cs_malloc(sizeof(double) * 3 * (size_t)(n * n));
    double *off = cs_malloc(sizeof(double) * (size_t)n);
    for (int64_t i = 0; i < n; ++i) {
        double s = (double)i / (double)(n - 1);
        off[i] = 0.1 * (double)(n - 1) * (s + 0.15 * s * s);
    }
    const double c = sqrt(0.5);
    for (int64_t i = 0; i < n; ++i)
        for (int64_t j = 0; j < n; ++j) {
            /* intersection of x c + y c = off[i] and x c - y c = off[j] */
            double *p = pos + 3 * (i * n + j);
            p[0] = (off[i] + off[j]) / (2 * c), p[1] = (off[i] - off[j]) / (2 * c), p[2] = 0;
        }
    cs_section *sec;
    cs_rod_edge_props props = section_props(2e9, 0.01, 0.002, &sec);
    int64_t nseg = 2 * n * (n - 1), k = 0;
    cs_linkage_segment_def *segs = cs_malloc(sizeof *segs * (size_t)nseg);
    for (int fam = 0; fam < 2; ++fam)
        for (int64_t i = 0; i < n; ++i)
            for (int64_t j = 0; j + 1 < n; ++j) {
                cs_linkage_segment_def s = cs_linkage_segment_def_default();
                s.joint_start = fam ? j * n + i : i * n + j;
                s.joint_end = fam ? (j + 1) * n + i : i * n + j + 1;
                s.props = props;
                s.rod = fam * n + i;
                segs[k++] = s;
            }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = n * n, def.joint_positions = pos, def.nsegments = nseg, def.segments = segs;
    /* The joints open from 90° to 110° on average. */
    bench_result r = deploy(def, 110.0 * CS_PI / 180.0, 1e-3 * 0.1 * (double)n, false, njoints);
    cs_free(pos), cs_free(off), cs_free(segs);
    cs_section_destroy(&sec);
    return r;
}

/* A real X-shell: OBJ line graph + ElasticRods cross-section, deployed to ᾱ = 1.6232 rad. */
static bench_result real_linkage(const char *obj, const char *section_json, double scale, int64_t *njoints)
{
    bench_result r;
    memset(&r, 0, sizeof r);
    cs_error err;
    cs_section_json sj;
    if (cs_section_json_load(section_json, &sj, &err) != CS_OK) {
        fprintf(stderr, "bench: %s\n", err.message);
        r.status = err.status;
        return r;
    }
    cs_section *sec;
    cs_linkage_obj_def od = cs_linkage_obj_def_default();
    od.props = section_props(sj.young, sj.section.width, sj.section.height, &sec);
    od.props.GJ = sj.young / (2 * (1 + sj.poisson)) * cs_section_properties(sec)->J;
    od.scale = scale;
    cs_linkage_obj imp;
    if (cs_linkage_def_from_obj(obj, &od, &imp, &err) != CS_OK) {
        fprintf(stderr, "bench: %s\n", err.message);
        r.status = err.status;
    } else {
        r = deploy(imp.def, 1.6232, 1e-3, true, njoints); /* 1e-3 of the linkage's size */
    }
    cs_linkage_obj_free(&imp);
    cs_section_destroy(&sec);
    return r;
}

void bench_linkages(int reps, bool quick)
{
    const int64_t sizes[] = {10, 20, 40};
    int nsizes = !bench_selected("deploy: graded grid") ? 0 : quick ? 1 : 3, first = 0;
    /* CS_BENCH_GRID=n: only the graded grid of n x n joints (10, 20 or 40) */
    if (getenv("CS_BENCH_GRID"))
        for (int k = 0; k < 3; ++k)
            if (sizes[k] == atol(getenv("CS_BENCH_GRID"))) first = k, nsizes = k + 1;
    for (int k = first; k < nsizes; ++k) {
        bench_result runs[16];
        int64_t nj = 0;
        int r = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = graded_grid(sizes[k], &nj), ++r;
        bench_report("deploy: graded grid", nj, runs, r);
    }
    static const struct {
        const char *name, *obj, *section;
        double scale;
    } real[] = {
        {"deploy: nonuniform", "tests/data/elasticrods/nonuniform_linkage.obj",
         "tests/data/elasticrods/cross_sections/Rectangle.json", 1.0},
        {"deploy: AsymmOverhang", "tests/data/elasticrods/AsymmOverhanging2BumpsArchitecturalScale.obj",
         "tests/data/elasticrods/cross_sections/Rectangle_12x8.json", 1.0},
    };
    for (size_t k = 0; k < sizeof real / sizeof real[0] && !(quick && k > 0); ++k) {
        if (!bench_selected(real[k].name)) continue;
        bench_result runs[16];
        int64_t nj = 0;
        int r = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = real_linkage(real[k].obj, real[k].section, real[k].scale, &nj), ++r;
        bench_report(real[k].name, nj, runs, r);
    }
    /* bench/data/lattice12_rbf.json: 12 x 12 C-shell lattice (144 joints, 264 curved segments of
     * 10 edges), made by `cshell generate lattice --nx 12 --ny 12 --dx 0.07 --dy 0.07
     * --control-points 2 --edges-per-segment 10 --edit rbf:strength=0.085,extent=0.2
     * --deploy-angle 75 --deploy-steps 40`; 90 to 75 degrees, through a snap-through at 85 */
    if (!quick && bench_selected("deploy: C-shell 12x12")) {
        bench_result runs[16];
        int64_t nj = 0;
        int r = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = design_scene("bench/data/lattice12_rbf.json", &nj), ++r;
        bench_report("deploy: C-shell 12x12", nj, runs, r);
    }
}
