/* Structural-analysis benchmarks: the 12 x 12 bench C-shell (bench/data/lattice12_rbf.json),
 * deployed once to its target angle, then its self-weight equilibrium on pins at the four corner
 * joints with the opening angles locked (as `cshell analyze` with a self-weight load file), and
 * its 6 lowest vibration modes there (lumped mass). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"

/* The joints at the corners of the layout: extremes of x + y and x − y in the deployed state. */
static void corner_joints(const cs_linkage *lk, int64_t corner[4])
{
    const double *q = cs_linkage_state(lk);
    double best[4] = {INFINITY, INFINITY, INFINITY, INFINITY};
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        const double *p = q + cs_linkage_joint_var(lk, j) + CS_LINKAGE_P;
        double score[4] = {p[0] + p[1], -p[0] - p[1], p[0] - p[1], p[1] - p[0]};
        for (int k = 0; k < 4; ++k)
            if (score[k] < best[k]) best[k] = score[k], corner[k] = j;
    }
}

static bench_result self_weight(cs_linkage *lk, const bool *fixed, const cs_linkage_snapshot *deployed)
{
    bench_result r;
    memset(&r, 0, sizeof r);
    cs_linkage_snapshot_restore(deployed, lk);
    cs_error err;
    cs_model m = cs_linkage_model(lk);
    cs_newton_def nd = cs_newton_def_default();
    nd.max_iter = 200, nd.energy_tol = 0;
    cs_newton *s = cs_newton_create(&m, fixed, &nd, &err);
    r.nvars = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)r.nvars);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)r.nvars);
    cs_newton_report rep;
    r.status = s ? cs_newton_solve(s, q, &rep, &err) : err.status;
    if (r.status != CS_OK) fprintf(stderr, "bench: self-weight: %s\n", err.message);
    else
        r = (bench_result){rep.seconds_total, rep.seconds_factor, rep.seconds_assembly, rep.seconds_energy,
                           rep.iterations, r.nvars, rep.factorizations, CS_OK};
    cs_newton_destroy(&s);
    cs_free(q);
    return r;
}

static bench_result modes(cs_linkage *lk, const bool *fixed, double hz[6])
{
    bench_result r;
    memset(&r, 0, sizeof r);
    cs_linkage_modes_def md = cs_linkage_modes_def_default();
    md.metric = CS_MODES_MASS, md.fixed = fixed;
    double vals[6];
    cs_eigen_report er;
    cs_error err;
    double t0 = cs_clock_seconds();
    r.status = cs_linkage_lowest_modes(lk, &md, 6, vals, NULL, &er, &err);
    r.total = cs_clock_seconds() - t0;
    r.nvars = cs_linkage_nvars(lk), r.factorizations = er.factorizations, r.iterations = (int)er.solves;
    if (r.status != CS_OK) fprintf(stderr, "bench: modes: %s\n", err.message);
    for (int k = 0; k < 6; ++k) hz[k] = sqrt(fmax(vals[k], 0)) / (2 * CS_PI);
    return r;
}

void bench_analysis(int reps)
{
    if (!bench_selected("analyze: C-shell 12x12")) return;
    const char *path = "bench/data/lattice12_rbf.json";
    cs_error err;
    cs_linkage_file *f = cs_design_or_linkage_load(path, &err);
    cs_linkage *lk = f ? cs_linkage_file_create(f, &err) : NULL;
    if (!lk) {
        fprintf(stderr, "bench: %s: %s\n", path, err.message);
        cs_linkage_file_destroy(&f);
        return;
    }
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_deploy_def dd = cs_deploy_def_default();
    dd.target_angle = cs_linkage_file_deployment(f).angle;
    dd.perturbation = 1e-3, dd.perturbation_relative = true;
    cs_deploy_step steps[40];
    cs_status st = cs_linkage_deploy(lk, q, &dd, steps, &err);
    cs_free(q);
    bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
    int64_t corner[4];
    corner_joints(lk, corner);
    cs_linkage_support sup[4];
    for (int k = 0; k < 4; ++k) sup[k] = (cs_linkage_support){corner[k], CS_SUPPORT_PINNED, {0, 0, 0}};
    cs_linkage_loads L = cs_linkage_loads_default();
    L.gravity[2] = -9.81;
    cs_linkage_snapshot *deployed = NULL;
    if (st == CS_OK) st = cs_linkage_support_mask(lk, 4, sup, CS_HOLD_LOCKED, fixed, &err);
    if (st == CS_OK) st = cs_linkage_set_loads(lk, &L, &err);
    if (st == CS_OK && !(deployed = cs_linkage_snapshot_create(lk, &err))) st = err.status;
    if (st != CS_OK) {
        fprintf(stderr, "bench: %s: analysis set-up: %s\n", path, err.message);
    } else {
        bench_result runs[16];
        int r = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = self_weight(lk, fixed, deployed), ++r;
        bench_report("analyze: C-shell 12x12 self-weight", cs_linkage_njoints(lk), runs, r);
        double hz[6];
        for (r = 0; bench_reps_left(runs, r, reps);) runs[r] = modes(lk, fixed, hz), ++r;
        bench_report("analyze: C-shell 12x12 6 modes", cs_linkage_njoints(lk), runs, r);
        printf("  (modes of the loaded state: %.4g %.4g %.4g %.4g %.4g %.4g Hz)\n", hz[0], hz[1], hz[2], hz[3], hz[4],
               hz[5]);
    }
    cs_linkage_snapshot_destroy(&deployed);
    cs_free(fixed);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
}
