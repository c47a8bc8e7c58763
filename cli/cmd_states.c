/* `cshell states`: the distinct stable equilibria of a linkage at one average opening angle
 * (multistability, thesis §3.9 "Multi-Stability", Fig. 3.20; docs/cli.md). Deployments from the
 * start state forced up and down at every critical point and free (the lower side), then, from every
 * state found, perturbations along its softest modes re-solved at the same angle; the stable ones
 * (lowest eigenvalue of the reduced Hessian > 0), told apart after a rigid alignment of their
 * joints, are written as reloadable linkages with pictures and a summary. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/design_format.h"
#include "cshell/linkage_format.h"
#include "cshell/linkage_modes.h"
#include "cshell/linkage_picture.h"
#include "commands.h"

static const char cs_states_help[] =
    "usage: cshell states LINKAGE.json|DESIGN.json|LINKAGE.obj --angle DEG -o OUTDIR [options]\n\n"
    "Find the distinct stable equilibria of a linkage at the average opening angle DEG: deploy from\n"
    "its start state taking the up side at every critical point, the down side, and the side of\n"
    "lower energy; then push each state so found along its softest modes (both signs) and solve\n"
    "again at the same angle; keep the stable states (lowest eigenvalue of the reduced Hessian\n"
    "> 0) that differ after a rigid alignment of their joints.\n\n"
    "options:\n"
    "  -o, --output DIR    output directory (created): state_N.json, state_N.png, states.json,\n"
    "                      states.md, branch_up.csv, branch_down.csv, branch_free.csv\n"
    "      --angle DEG     the average opening angle, in (0, 180); required\n"
    "      --steps K       output states of each deployment (default: the file's, else 40)\n"
    "      --modes K       softest modes pushed along per state, in [0, 16] (default 4)\n"
    "      --amplitude A   push: A times the joints' xy diagonal, on the joint that moves most\n"
    "                      (default 0.3)\n"
    "      --tolerance T   two states are one when their aligned joints differ by at most T\n"
    "                      times the diagonal (rms; default 1e-6)\n"
    "      --section FILE  ElasticRods cross-section JSON (young in MPa) for an OBJ input\n"
    "  -h, --help          show this help\n\n"
    "exit codes: 0 success, 2 usage error, 3 invalid input, 4 file not readable or writable,\n"
    "5 no stable state found (the summary is written), 6 internal error.\n";

enum { MAX_STATES = 32, MAX_MODES = 16, NRUNS = 3 };

typedef struct states_args {
    const char *input, *outdir, *section;
    double angle, amplitude, tolerance;
    int steps, modes;
} states_args;

enum { OPT_OUTPUT, OPT_ANGLE, OPT_STEPS, OPT_MODES, OPT_AMPLITUDE, OPT_TOLERANCE, OPT_SECTION, OPT_HELP };
static const cs_cli_option states_options[] = {
    [OPT_OUTPUT] = {"output", 'o', true},       [OPT_ANGLE] = {"angle", 0, true},
    [OPT_STEPS] = {"steps", 0, true},           [OPT_MODES] = {"modes", 0, true},
    [OPT_AMPLITUDE] = {"amplitude", 0, true},   [OPT_TOLERANCE] = {"tolerance", 0, true},
    [OPT_SECTION] = {"section", 0, true},       [OPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

static bool states_option(int k, const char *v, states_args *a)
{
    switch (k) {
    case OPT_OUTPUT: a->outdir = v; return true;
    case OPT_ANGLE: return cs_cli_number("states", "angle", v, 0, 180, true, &a->angle);
    case OPT_STEPS: return cs_cli_int("states", "steps", v, 1, 100000, &a->steps);
    case OPT_MODES: return cs_cli_int("states", "modes", v, 0, MAX_MODES, &a->modes);
    case OPT_AMPLITUDE: return cs_cli_positive("states", "amplitude", v, &a->amplitude);
    case OPT_TOLERANCE: return cs_cli_positive("states", "tolerance", v, &a->tolerance);
    case OPT_SECTION: a->section = v; return true;
    }
    return false;
}

/* One stable state found. */
typedef struct found_state {
    cs_linkage_snapshot *snap;
    double energy, max_von_mises, lowest; /* J, Pa, lowest eigenvalue (unit-mass metric, 1/s²) */
    char origin[96];                      /* how it was first found */
    int hits;                             /* how many searches ended on it */
} found_state;

typedef struct states_run {
    const states_args *a;
    cs_linkage_file *file;
    cs_linkage *lk;
    cs_linkage_snapshot *start;
    double *q, *vm, *modes, *p;
    double diag;
    int64_t n;
    found_state found[MAX_STATES];
    int nfound, K;
    cs_deploy_step *recs[NRUNS]; /* K + 1 each: start, then the output states */
    int nrecs[NRUNS];
} states_run;

/* Joint positions of state q into p (3 per joint). */
static void joints_of(const cs_linkage *lk, const double *q, double *p)
{
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j)
        for (int c = 0; c < 3; ++c) p[3 * j + c] = q[cs_linkage_joint_var(lk, j) + c];
}

/* Largest eigenvalue of a symmetric 4 x 4 matrix by cyclic Jacobi rotations. */
static double largest_eigenvalue4(double A[4][4])
{
    for (int sweep = 0; sweep < 50; ++sweep) {
        double off = 0;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j) off += A[i][j] * A[i][j];
        if (off < 1e-30) break;
        for (int i = 0; i < 4; ++i)
            for (int j = i + 1; j < 4; ++j) {
                if (A[i][j] == 0) continue;
                double th = 0.5 * (A[j][j] - A[i][i]) / A[i][j];
                double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1)), c = 1 / sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 4; ++k) {
                    double aki = A[k][i], akj = A[k][j];
                    A[k][i] = c * aki - s * akj, A[k][j] = s * aki + c * akj;
                }
                for (int k = 0; k < 4; ++k) {
                    double aik = A[i][k], ajk = A[j][k];
                    A[i][k] = c * aik - s * ajk, A[j][k] = s * aik + c * ajk;
                }
            }
    }
    double m = A[0][0];
    for (int i = 1; i < 4; ++i) m = fmax(m, A[i][i]);
    return m;
}

/* The rms distance of the n points a and b after the rigid motion (rotation and translation, no
 * mirroring) that best aligns b onto a: Horn's closed form (J. Opt. Soc. Am. A 4, 1987), the
 * largest eigenvalue of the 4 x 4 quaternion matrix of the centred cross-covariance. */
static double aligned_rms(const double *a, const double *b, int64_t n)
{
    double ca[3] = {0}, cb[3] = {0}, S[3][3] = {{0}}, ss = 0;
    for (int64_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) ca[c] += a[3 * i + c] / (double)n, cb[c] += b[3 * i + c] / (double)n;
    for (int64_t i = 0; i < n; ++i)
        for (int r = 0; r < 3; ++r) {
            double x = a[3 * i + r] - ca[r], y = b[3 * i + r] - cb[r];
            ss += x * x + y * y;
            for (int c = 0; c < 3; ++c) S[r][c] += (b[3 * i + r] - cb[r]) * (a[3 * i + c] - ca[c]);
        }
    double N[4][4] = {
        {S[0][0] + S[1][1] + S[2][2], S[1][2] - S[2][1], S[2][0] - S[0][2], S[0][1] - S[1][0]},
        {S[1][2] - S[2][1], S[0][0] - S[1][1] - S[2][2], S[0][1] + S[1][0], S[2][0] + S[0][2]},
        {S[2][0] - S[0][2], S[0][1] + S[1][0], -S[0][0] + S[1][1] - S[2][2], S[1][2] + S[2][1]},
        {S[0][1] - S[1][0], S[2][0] + S[0][2], S[1][2] + S[2][1], -S[0][0] - S[1][1] + S[2][2]},
    };
    double d2 = (ss - 2 * largest_eigenvalue4(N)) / (double)n;
    return sqrt(fmax(d2, 0.0));
}

/* The lowest eigenvalue of the reduced Hessian at lk's accepted state (unit-mass metric). */
static cs_status lowest_eigenvalue(cs_linkage *lk, double *lam, cs_error *err)
{
    cs_eigen_report rep;
    return cs_linkage_lowest_modes(lk, NULL, 1, lam, NULL, &rep, err);
}

/* The accepted state of r->lk, reached by `origin`: kept when stable and not yet found. */
static cs_status consider(states_run *r, const char *origin, cs_error *err)
{
    const cs_linkage_file *f = r->file;
    cs_linkage *lk = r->lk;
    double lam = NAN;
    cs_error e;
    if (lowest_eigenvalue(lk, &lam, &e) != CS_OK || !(lam > 0)) {
        printf("states: %s: not stable (lowest eigenvalue %.4g)\n", origin, lam);
        return CS_OK;
    }
    const double *q = cs_linkage_state(lk);
    int64_t nj = cs_linkage_njoints(lk);
    joints_of(lk, q, r->p);
    double *other = r->p + 3 * nj;
    for (int i = 0; i < r->nfound; ++i) {
        cs_linkage_snapshot *cur = cs_linkage_snapshot_create(lk, err);
        if (!cur) return err->status;
        cs_linkage_snapshot_restore(r->found[i].snap, lk);
        joints_of(lk, cs_linkage_state(lk), other);
        cs_linkage_snapshot_restore(cur, lk);
        cs_linkage_snapshot_destroy(&cur);
        double d = aligned_rms(r->p, other, nj) / r->diag;
        if (d <= r->a->tolerance) {
            ++r->found[i].hits;
            printf("states: %s: state %d again (aligned joints %.3g of the diagonal apart)\n", origin, i + 1, d);
            return CS_OK;
        }
    }
    if (r->nfound == MAX_STATES) return CS_OK;
    found_state *s = &r->found[r->nfound];
    if (!(s->snap = cs_linkage_snapshot_create(lk, err))) return err->status;
    s->energy = cs_linkage_energy(lk, q, NULL);
    s->lowest = lam;
    s->hits = 1;
    snprintf(s->origin, sizeof s->origin, "%s", origin);
    cs_status st = cs_linkage_von_mises(lk, q, cs_linkage_file_stress(f), NULL, &s->max_von_mises, err);
    if (st != CS_OK) return st;
    ++r->nfound;
    printf("states: %s: new stable state %d, energy %.10g J, lowest eigenvalue %.4g\n", origin, r->nfound, s->energy,
           lam);
    return CS_OK;
}

/* The three deployments from the start state: up, down and free at every critical point. */
static cs_status deploy_runs(states_run *r, cs_error *err)
{
    static const char *const names[NRUNS] = {"deployed, up at every critical point",
                                             "deployed, down at every critical point",
                                             "deployed, the lower side at every critical point"};
    for (int i = 0; i < NRUNS; ++i) {
        cs_linkage_snapshot_restore(r->start, r->lk);
        memcpy(r->q, cs_linkage_state(r->lk), sizeof(double) * (size_t)r->n);
        cs_deploy_def def = cs_deploy_def_default();
        def.target_angle = r->a->angle * CS_PI / 180, def.steps = r->K;
        def.perturbation = i == 0 ? 1.0 : i == 1 ? -1.0 : 0.0;
        def.materials = cs_linkage_file_stress(r->file);
        cs_deploy_step *rec = r->recs[i];
        memset(&rec[0], 0, sizeof rec[0]);
        rec[0].alpha_bar = r->q[cs_linkage_average_angle_index(r->lk)];
        rec[0].energy = cs_linkage_energy(r->lk, r->q, &rec[0].terms);
        cs_status st = cs_linkage_deploy(r->lk, r->q, &def, rec + 1, err);
        if (st < 0) return st;
        r->nrecs[i] = 1;
        while (r->nrecs[i] <= r->K && rec[r->nrecs[i]].status == CS_OK) ++r->nrecs[i];
        if (st == CS_OK) {
            if ((st = consider(r, names[i], err)) != CS_OK) return st;
        } else {
            printf("states: %s: %s (%s)\n", names[i], cs_status_name(st), err->message);
        }
        cs_error_clear(err);
    }
    return CS_OK;
}

/* From every state the deployments found: push along its softest modes, both signs, and solve at
 * the same angle (the states found so are not pushed again: the search stays bounded). */
static cs_status mode_pushes(states_run *r, cs_error *err)
{
    int k = r->a->modes;
    if (k == 0) return CS_OK;
    cs_model model = cs_linkage_model(r->lk);
    cs_newton_def nd = cs_newton_def_default();
    nd.max_iter = 500;
    cs_newton *solver = cs_newton_create(&model, cs_linkage_fixed(r->lk), &nd, err);
    if (!solver) return err->status;
    cs_status st = CS_OK;
    double vals[MAX_MODES];
    const int deployed = r->nfound;
    for (int i = 0; i < deployed && st == CS_OK; ++i) {
        cs_linkage_snapshot_restore(r->found[i].snap, r->lk);
        cs_eigen_report er;
        cs_error e;
        if (cs_linkage_lowest_modes(r->lk, NULL, k, vals, r->modes, &er, &e) != CS_OK) {
            printf("states: state %d: no modes (%s)\n", i + 1, e.message);
            continue;
        }
        for (int m = 0; m < k && st == CS_OK; ++m)
            for (int s = -1; s <= 1 && st == CS_OK; s += 2) {
                const double *v = r->modes + (size_t)m * (size_t)r->n;
                double vmax = 0;
                for (int64_t j = 0; j < cs_linkage_njoints(r->lk); ++j)
                    for (int c = 0; c < 3; ++c) vmax = fmax(vmax, fabs(v[cs_linkage_joint_var(r->lk, j) + c]));
                if (!(vmax > 0)) continue;
                cs_linkage_snapshot_restore(r->found[i].snap, r->lk);
                const double *q0 = cs_linkage_state(r->lk);
                double amp = s * r->a->amplitude * r->diag / vmax;
                for (int64_t j = 0; j < r->n; ++j) r->q[j] = q0[j] + amp * v[j];
                cs_newton_report rep;
                cs_status ns = cs_newton_solve(solver, r->q, &rep, &e);
                char origin[96];
                snprintf(origin, sizeof origin, "state %d pushed along mode %d %s", i + 1, m + 1, s > 0 ? "+" : "-");
                if (ns == CS_ERR_NOMEM) st = cs_error_set(err, ns, "%s", e.message);
                else if (ns != CS_OK) printf("states: %s: %s\n", origin, cs_status_name(ns));
                else st = consider(r, origin, err);
            }
    }
    cs_newton_destroy(&solver);
    return st;
}

/* ---- outputs ------------------------------------------------------------------------------ */

static const char *const branch_names[NRUNS] = {"branch_up.csv", "branch_down.csv", "branch_free.csv"};

static cs_status write_branch(const char *path, const cs_deploy_step *rec, int nrec, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(path, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "step,angle_deg,energy,torque,max_von_mises,stable,branch,limit_point,energy_released\n");
    for (int k = 0; k < nrec; ++k)
        cs_atomic_printf(f, err, "%d,%.10g,%.12g,%.12g,%.10g,%s,%d,%s,%.12g\n", k, rec[k].alpha_bar * 180 / CS_PI,
                         rec[k].energy, rec[k].torque, rec[k].max_von_mises,
                         k == 0 ? "" : rec[k].stable ? "true" : "false", rec[k].branch,
                         k == 0 ? "" : rec[k].limit_point ? "true" : "false", rec[k].energy_released);
    return cs_atomic_commit(&f, err);
}

static cs_status write_summary(states_run *r, const char *json, const char *md, const int *order, cs_error *err)
{
    cs_atomic_file *f = cs_atomic_open(json, err);
    if (!f) return err->status;
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.states/1\",\n");
    cs_cli_json_string(f, err, "input", r->a->input);
    cs_atomic_printf(f, err, "  \"angle_deg\": %.17g,\n  \"tolerance\": %.17g,\n  \"states\": [\n", r->a->angle,
                     r->a->tolerance);
    for (int i = 0; i < r->nfound; ++i) {
        const found_state *s = &r->found[order[i]];
        cs_atomic_printf(f, err, "    {\"file\": \"state_%d.json\", \"picture\": \"state_%d.png\", ", i + 1, i + 1);
        cs_atomic_printf(f, err, "\"energy\": %.17g, \"max_von_mises\": %.17g, \"lowest_eigenvalue\": %.17g, ",
                         s->energy, s->max_von_mises, s->lowest);
        cs_atomic_printf(f, err, "\"found_by\": \"%s\", \"found\": %d}%s\n", s->origin, s->hits,
                         i + 1 < r->nfound ? "," : "");
    }
    cs_atomic_printf(f, err, "  ]\n}\n");
    cs_status st = cs_atomic_commit(&f, err);
    if (st != CS_OK || !(f = cs_atomic_open(md, err))) return st != CS_OK ? st : err->status;
    cs_atomic_printf(f, err, "# Stable states of %s at %.6g deg\n\n", r->a->input, r->a->angle);
    cs_atomic_printf(f, err, "| state | energy (J) | max von Mises (MPa) | lowest eigenvalue (1/s²) | found by | "
                             "found |\n");
    cs_atomic_printf(f, err, "|---|---|---|---|---|---|\n");
    for (int i = 0; i < r->nfound; ++i) {
        const found_state *s = &r->found[order[i]];
        cs_atomic_printf(f, err, "| [%d](state_%d.json) | %.10g | %.6g | %.6g | %s | %d |\n", i + 1, i + 1, s->energy,
                         s->max_von_mises * 1e-6, s->lowest, s->origin, s->hits);
    }
    return cs_atomic_commit(&f, err);
}

static cs_status write_outputs(states_run *r, cs_error *err)
{
    int order[MAX_STATES];
    for (int i = 0; i < r->nfound; ++i) order[i] = i;
    for (int i = 1; i < r->nfound; ++i) /* by energy */
        for (int j = i; j > 0 && r->found[order[j]].energy < r->found[order[j - 1]].energy; --j) {
            int t = order[j];
            order[j] = order[j - 1], order[j - 1] = t;
        }
    char names[2 * MAX_STATES][32];
    const char *list[2 * MAX_STATES + NRUNS + 3];
    int nl = 0;
    for (int i = 0; i < r->nfound; ++i) {
        snprintf(names[2 * i], sizeof names[0], "state_%d.json", i + 1);
        snprintf(names[2 * i + 1], sizeof names[0], "state_%d.png", i + 1);
        list[nl++] = names[2 * i], list[nl++] = names[2 * i + 1];
    }
    int first_fixed = nl;
    list[nl++] = "states.json", list[nl++] = "states.md";
    for (int i = 0; i < NRUNS; ++i) list[nl++] = branch_names[i];
    list[nl] = NULL;
    cs_atomic_dir *out = cs_atomic_dir_open(r->a->outdir, list, err);
    if (!out) return err->status;
    cs_status st = CS_OK;
    cs_linkage_deployment dep = {NAN, NAN, r->K, 0.0};
    for (int i = 0; i < r->nfound && st == CS_OK; ++i) {
        const found_state *s = &r->found[order[i]];
        cs_linkage_snapshot_restore(s->snap, r->lk);
        st = cs_linkage_file_write(r->file, r->lk, &dep, cs_atomic_dir_file(out, 2 * i), err);
        if (st == CS_OK)
            st = cs_linkage_von_mises(r->lk, cs_linkage_state(r->lk), cs_linkage_file_stress(r->file), r->vm, NULL,
                                      err);
        char title[32], sub[160];
        snprintf(title, sizeof title, "state %d", i + 1);
        snprintf(sub, sizeof sub, "average opening angle %.2f deg, energy %.6g J, max von Mises %.4g MPa", r->a->angle,
                 s->energy, s->max_von_mises * 1e-6);
        cs_linkage_picture_def pd = cs_linkage_picture_def_default();
        pd.title = title, pd.subtitle = sub;
        if (st == CS_OK) st = cs_linkage_picture_png(cs_atomic_dir_file(out, 2 * i + 1), r->lk, r->vm, &pd, err);
    }
    if (st == CS_OK)
        st = write_summary(r, cs_atomic_dir_file(out, first_fixed), cs_atomic_dir_file(out, first_fixed + 1), order,
                           err);
    for (int i = 0; i < NRUNS && st == CS_OK; ++i)
        st = write_branch(cs_atomic_dir_file(out, first_fixed + 2 + i), r->recs[i], r->nrecs[i], err);
    if (st == CS_OK) st = cs_atomic_dir_commit(&out, err);
    cs_atomic_dir_abort(&out);
    return st;
}

/* ---- the command --------------------------------------------------------------------------- */

static int states_go(states_run *r, cs_error *err)
{
    cs_status st = CS_OK;
    r->n = cs_linkage_nvars(r->lk);
    int64_t nj = cs_linkage_njoints(r->lk);
    r->K = r->a->steps > 0 ? r->a->steps : cs_linkage_file_deployment(r->file).steps;
    r->q = cs_malloc(sizeof(double) * (size_t)r->n);
    r->vm = cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(r->lk));
    r->modes = cs_malloc(sizeof(double) * (size_t)r->n * (size_t)(r->a->modes > 0 ? r->a->modes : 1));
    r->p = cs_malloc(sizeof(double) * 6 * (size_t)nj);
    for (int i = 0; i < NRUNS; ++i) r->recs[i] = cs_calloc((size_t)r->K + 1, sizeof *r->recs[i]);
    if (!r->q || !r->vm || !r->modes || !r->p || !r->recs[0] || !r->recs[1] || !r->recs[2] ||
        !(r->start = cs_linkage_snapshot_create(r->lk, err))) {
        cs_cli_error("out of memory");
        return CS_EXIT_INTERNAL;
    }
    const double *q0 = cs_linkage_state(r->lk);
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int64_t j = 0; j < nj; ++j)
        for (int c = 0; c < 2; ++c) {
            double v = q0[cs_linkage_joint_var(r->lk, j) + c];
            lo[c] = fmin(lo[c], v), hi[c] = fmax(hi[c], v);
        }
    r->diag = hypot(hi[0] - lo[0], hi[1] - lo[1]);
    if (!(r->diag > 0)) r->diag = 1.0;
    if ((st = deploy_runs(r, err)) == CS_OK && (st = mode_pushes(r, err)) == CS_OK) st = write_outputs(r, err);
    if (st != CS_OK) {
        cs_cli_error("%s: %s", r->a->input, err->message);
        return cs_cli_exit_code(st);
    }
    printf("states: %d stable state%s at %.6g deg; outputs in %s\n", r->nfound, r->nfound == 1 ? "" : "s", r->a->angle,
           r->a->outdir);
    if (r->nfound == 0) {
        cs_cli_error("%s: no stable state found at %.6g deg", r->a->input, r->a->angle);
        return CS_EXIT_NOT_CONVERGED;
    }
    return CS_EXIT_OK;
}

int cs_cmd_states(int argc, char **argv)
{
    states_args a = {NULL, NULL, NULL, NAN, 0.3, 1e-6, 0, 4};
    cs_cli_args it;
    cs_cli_args_init(&it, "states", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, states_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == OPT_HELP) {
            fputs(cs_states_help, stdout);
            return CS_EXIT_OK;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a.input) return cs_cli_usage_error("states", "unexpected argument '%s'", value);
            a.input = value;
        } else if (!states_option(k, value, &a)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a.input) return cs_cli_usage_error("states", "missing the linkage file");
    if (!a.outdir) return cs_cli_usage_error("states", "missing the output directory (-o DIR)");
    if (isnan(a.angle)) return cs_cli_usage_error("states", "missing the angle (--angle DEG)");
    bool obj = cs_cli_ends_with(a.input, ".obj");
    if (obj != (a.section != NULL))
        return cs_cli_usage_error("states", obj ? "an OBJ linkage needs its cross-section (--section FILE.json)"
                                                : "'--section' is for OBJ inputs");
    cs_error err;
    cs_error_clear(&err);
    states_run r;
    memset(&r, 0, sizeof r);
    r.a = &a;
    r.file = obj ? cs_linkage_file_from_obj(a.input, a.section, &err) : cs_design_or_linkage_load(a.input, &err);
    int code = CS_EXIT_OK;
    if (!r.file) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    if (!(r.lk = cs_linkage_file_create(r.file, &err))) {
        cs_cli_error("%s: %s", a.input, err.message);
        code = cs_cli_exit_code(err.status);
    }
    if (code == CS_EXIT_OK) code = states_go(&r, &err);
    for (int i = 0; i < r.nfound; ++i) cs_linkage_snapshot_destroy(&r.found[i].snap);
    cs_linkage_snapshot_destroy(&r.start);
    for (int i = 0; i < NRUNS; ++i) cs_free(r.recs[i]);
    cs_free(r.q), cs_free(r.vm), cs_free(r.modes), cs_free(r.p);
    cs_linkage_destroy(&r.lk);
    cs_linkage_file_destroy(&r.file);
    return code;
}
