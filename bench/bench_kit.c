/* Kit benchmark: stage 1 of the kit optimization (thesis §5.7, eq. 5.12; docs/kit.md) on five of the
 * ten-design examples (examples/kit/designs/c01..c05.json, 4 × 4 lattices under Möbius edits), 8
 * linear, 2 end and 6 angular parts, as `cshell kit --stage1-iterations N` runs it: designs,
 * variables, iterations, evaluations, time and its share in the equilibrium solves (rest and
 * deployed Newton solves). The thesis' first stage took 1019 steps (§5.8); the goal here is stage 1
 * of such a set in under 2 minutes on two cores. */
#include <stdio.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"

enum { NDESIGNS = 5 };

/* One design: its files, its rationalization and its preservation energy against its curved original
 * deployed as the file says. */
typedef struct kit_bench_design {
    cs_design_file *df;
    cs_linkage_file *lf;
    cs_kit_rational *r;
    cs_kit_preserve *pv;
} kit_bench_design;

static cs_status load(kit_bench_design *d, const char *path, cs_error *err)
{
    cs_kit_rational_def rd = cs_kit_rational_def_default();
    if (!(d->df = cs_design_file_load(path, err)) || !(d->lf = cs_design_file_linkage(d->df, err)) ||
        !(d->r = cs_kit_rational_create(cs_linkage_file_def(d->lf), &rd, err)))
        return err->status;
    cs_linkage *curved = cs_linkage_file_create(d->lf, err);
    if (!curved) return err->status;
    cs_linkage_deployment dep = cs_linkage_file_deployment(d->lf);
    cs_deploy_def dd = cs_deploy_def_default();
    dd.target_angle = dep.angle, dd.steps = dep.steps, dd.perturbation = dep.perturbation;
    int64_t n = cs_linkage_nvars(curved), nj = cs_linkage_njoints(curved);
    double *q = cs_malloc(sizeof(double) * (size_t)(n + 3 * nj));
    cs_status st = q ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (st == CS_OK) memcpy(q, cs_linkage_state(curved), sizeof(double) * (size_t)n);
    if (st == CS_OK && (st = cs_linkage_deploy(curved, q, &dd, NULL, err)) > CS_OK) st = CS_OK;
    if (st == CS_OK) cs_linkage_joint_positions(curved, cs_linkage_state(curved), q + n);
    cs_kit_preserve_def pd = cs_kit_preserve_def_default();
    pd.deploy = dd;
    if (st == CS_OK && !(d->pv = cs_kit_preserve_create(d->r, q + n, &pd, err))) st = err->status;
    cs_free(q);
    cs_linkage_destroy(&curved);
    return st;
}

/* Equilibrium solves of every design so far and their time. */
static void solve_stats(const kit_bench_design *d, int64_t *solves, double *seconds)
{
    *solves = 0, *seconds = 0;
    for (int k = 0; k < NDESIGNS; ++k) {
        int64_t n;
        double s;
        cs_kit_preserve_solve_stats(d[k].pv, &n, &s);
        *solves += n, *seconds += s;
    }
}

/* The stage's line: its solves are those since (solves0, seconds0), the setup's excluded. */
static void report(const char *name, const kit_bench_design *d, int64_t nv, const cs_opt_report *rep, double secs,
                   double setup, int64_t solves0, double seconds0)
{
    int64_t solves;
    double solve_secs;
    solve_stats(d, &solves, &solve_secs);
    solves -= solves0, solve_secs -= seconds0;
    printf("%-22s %9d designs, %lld variables: %s after %lld iterations (%lld evaluations, %lld failed), %.1f s "
           "(%.2f s per iteration); %lld equilibrium solves, %.0f %% of the time in them (setup: %.1f s)\n",
           name, NDESIGNS, (long long)nv, cs_opt_status_name(rep->status), (long long)rep->iterations,
           (long long)rep->evaluations, (long long)rep->failed_evaluations, secs,
           rep->iterations > 0 ? secs / (double)rep->iterations : 0.0, (long long)solves,
           secs > 0 ? 100 * solve_secs / secs : 0.0, setup);
}

void bench_kit(bool quick)
{
    const char *name = "kit: stage 1";
    if (!bench_selected(name)) return;
    cs_error err;
    kit_bench_design d[NDESIGNS];
    memset(d, 0, sizeof d);
    cs_kit_element *el = NULL;
    double *q = NULL;
    cs_kit_projection *pr = NULL;
    cs_kit_opt *o = NULL;
    double t0 = cs_clock_seconds();
    cs_status st = CS_OK;
    int64_t nv = 0, nel = 0;
    for (int k = 0; k < NDESIGNS && st == CS_OK; ++k) {
        char path[64];
        snprintf(path, sizeof path, "examples/kit/designs/c%02d.json", k + 1);
        st = load(&d[k], path, &err);
        if (st == CS_OK) nv += cs_kit_rational_nvars(d[k].r), nel += cs_kit_rational_nelements(d[k].r);
    }
    if (st == CS_OK) {
        el = cs_malloc(sizeof *el * (size_t)nel), q = cs_malloc(sizeof(double) * (size_t)nv);
        st = el && q ? CS_OK : cs_error_set(&err, CS_ERR_NOMEM, "out of memory");
    }
    for (int64_t k = 0, v0 = 0, e0 = 0; k < NDESIGNS && st == CS_OK; ++k) {
        int64_t n = cs_kit_rational_nelements(d[k].r);
        memcpy(q + v0, cs_kit_rational_q0(d[k].r), sizeof(double) * (size_t)cs_kit_rational_nvars(d[k].r));
        for (int64_t j = 0; j < n; ++j) el[e0 + j] = cs_kit_rational_elements(d[k].r)[j], el[e0 + j].var += v0;
        v0 += cs_kit_rational_nvars(d[k].r), e0 += n;
    }
    cs_kit_projection_def pd = cs_kit_projection_def_default();
    pd.nparts[CS_KIT_LINEAR] = 8, pd.nparts[CS_KIT_END] = 2, pd.nparts[CS_KIT_ANGULAR] = 6, pd.weight = 1000;
    double P;
    if (st == CS_OK && !(pr = cs_kit_projection_create(nv, nel, el, &pd, &err))) st = err.status;
    if (st == CS_OK && (st = cs_kit_projection_solve(pr, q, &P, &err)) > CS_OK) st = CS_OK;
    cs_kit_preserve *pv[NDESIGNS];
    for (int k = 0; k < NDESIGNS; ++k) pv[k] = d[k].pv;
    cs_kit_opt_def od = cs_kit_opt_def_default();
    if (st == CS_OK && !(o = cs_kit_opt_create(NDESIGNS, pv, pr, q, &od, &err))) st = err.status;
    double setup = cs_clock_seconds() - t0;
    if (st == CS_OK) {
        int64_t solves0; /* the setup's (the start equilibria) are not the stage's */
        double seconds0;
        solve_stats(d, &solves0, &seconds0);
        cs_opt_report rep;
        double t1 = cs_clock_seconds();
        st = cs_kit_opt_stage1(o, q, quick ? 10 : 200, &rep, &err);
        double secs = cs_clock_seconds() - t1;
        if (st >= CS_OK) report(name, d, nv, &rep, secs, setup, solves0, seconds0);
    }
    if (st < CS_OK) printf("%-22s failed: %s\n", name, err.message);
    cs_kit_opt_destroy(&o);
    cs_kit_projection_destroy(&pr);
    for (int k = 0; k < NDESIGNS; ++k) {
        cs_kit_preserve_destroy(&d[k].pv);
        cs_kit_rational_destroy(&d[k].r);
        cs_linkage_file_destroy(&d[k].lf);
        cs_design_file_destroy(&d[k].df);
    }
    cs_free(el), cs_free(q);
}
