/* cshell benchmarks (bench.c: single rods; bench_linkage.c: deployments; bench_kit.c: the kit's stage 1): fixed scenes of growing size, medians over repeated runs, and the
 * share of time in each stage (factorization, assembly, energy, rest).
 *   cshell_bench [--quick]   --quick: smaller sizes and a single repetition */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"
#include "geom/vec3.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* A steel strip (20 mm x 2 mm) of ne edges of 1 mm (length ne mm), one full Newton solve:
 * - cantilever: clamped at one end, tip load bending it by 30% of its length (PL²/EI = 1);
 * - tensioned: clamped at both ends, stretched by 0.1%, sagging under 100x its weight.
 * Edges keep their length as the rod grows: at fixed length, 1e5 edges would make the
 * stiffness ratio EI/h³ : T/L (or EI/L³) exceed what a double-precision Cholesky resolves
 * (the factorization then reports an indefinite matrix from round-off alone). Pure bending
 * still has condition ~ n³, so the cantilever stops at 1e4 edges. */
static bench_result strip(int64_t ne, bool tensioned)
{
    const double L = 1e-3 * (double)ne, E = 2.1e11, w = 0.02, h = 0.002;
    const double EI_weak = E * w * h * h * h / 12, EI_strong = E * h * w * w * w / 12;
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)(ne + 1));
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)ne);
    for (int64_t k = 0; k <= ne; ++k) v3_set(pts + 3 * k, L * (double)k / (double)ne, 0, 0);
    for (int64_t k = 0; k < ne; ++k)
        props[k] = (cs_rod_edge_props){E * w * h, {EI_strong, 0, EI_weak}, 0.3 * E * w * h * h * h / 3,
                                       7850 * w * h};
    cs_rod_def def = cs_rod_def_default();
    double d2[3] = {0, 0, 1};
    def.nv = ne + 1, def.rest_points = pts, def.props = props, def.rest_d2 = d2;
    cs_error err;
    cs_rod *rod = cs_rod_create(&def, &err);
    cs_rod_problem *p = cs_rod_problem_create(rod, &err);
    cs_rod_problem_clamp(p, 0, &err);
    if (tensioned) {
        cs_rod_problem_clamp(p, 1, &err);
        double g[3] = {0, 0, -981.0};
        cs_rod_problem_set_gravity(p, g, &err);
    } else {
        double f[3] = {0, 0, -EI_weak / (L * L)};
        cs_rod_problem_add_force(p, ne, f, &err);
    }
    cs_model m = cs_rod_problem_model(p);
    cs_newton_def nd = cs_newton_def_default();
    nd.max_iter = 500;
    cs_newton *s = cs_newton_create(&m, cs_rod_problem_fixed(p), &nd, &err);
    double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(rod));
    cs_rod_rest_state(rod, x);
    if (tensioned) {
        for (int64_t k = 0; k <= ne; ++k) x[3 * k] *= 1.001;
        cs_rod_set_state(rod, x, &err);
    }
    cs_newton_report rep;
    cs_newton_solve(s, x, &rep, &err);
    bench_result r = {rep.seconds_total, rep.seconds_factor, rep.seconds_assembly, rep.seconds_energy,
                      rep.iterations, cs_rod_nvars(rod), rep.factorizations, rep.status};
    cs_free(x), cs_free(pts), cs_free(props);
    cs_newton_destroy(&s);
    cs_rod_problem_destroy(&p);
    cs_rod_destroy(&rod);
    return r;
}

int bench_reps_left(const bench_result *runs, int done, int reps)
{
    if (done >= reps) return 0;
    return (done == 1 && runs[0].total > 60.0) ? 0 : reps - done;
}

void bench_header(int reps)
{
    printf("cshell %s benchmarks (median of %d runs; shares of the total solve time)\n", cs_version(), reps);
    printf("%-22s %9s %9s %6s %7s %10s %10s %8s %8s %8s %8s\n", "scene", "size", "vars", "iters", "factors",
           "time [s]", "s/iter", "factor", "assembly", "energy", "other");
}

void bench_report(const char *name, int64_t size, bench_result *runs, int reps)
{
    double t[16], per[16], fac[16], asm_[16], en[16];
    for (int k = 0; k < reps; ++k) {
        t[k] = runs[k].total;
        per[k] = runs[k].total / (runs[k].iterations > 0 ? runs[k].iterations : 1);
        fac[k] = runs[k].factor / runs[k].total;
        asm_[k] = runs[k].assembly / runs[k].total;
        en[k] = runs[k].energy / runs[k].total;
    }
    double mt = median(t, reps), mp = median(per, reps), mf = median(fac, reps), ma = median(asm_, reps),
           me = median(en, reps);
    printf("%-22s %9lld %9lld %6d %7lld %10.4f %10.5f %7.1f%% %7.1f%% %7.1f%% %7.1f%%  %s\n", name,
           (long long)size, (long long)runs[0].nvars, runs[0].iterations, (long long)runs[0].factorizations, mt,
           mp, 100 * mf, 100 * ma, 100 * me, 100 * (1 - mf - ma - me), cs_status_name(runs[0].status));
    if (reps == 1) printf("%-22s (single run: --quick, or the first run took over 60 s)\n", "");
}

bool bench_selected(const char *name)
{
    const char *only = getenv("CS_BENCH_ONLY");
    return !only || strstr(name, only) != NULL;
}

int main(int argc, char **argv)
{
    bool quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    const int reps = quick ? 1 : getenv("CS_BENCH_REPS") ? atoi(getenv("CS_BENCH_REPS")) : 3; /* CS_BENCH_REPS: runs per scene */
    const int64_t sizes[] = {1000, 10000, 100000};
    const int nsizes = quick ? 2 : 3;
    bench_header(reps);
    printf("(size: edges for rods, joints for linkages; deployments: %s steps, iterations summed)\n",
           getenv("CS_STEPS") ? getenv("CS_STEPS") : "40");
    for (int k = 0; k < nsizes && bench_selected("rod: tensioned strip"); ++k) {
        bench_result runs[16];
        int r = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = strip(sizes[k], true), ++r;
        bench_report("rod: tensioned strip", sizes[k], runs, r);
    }
    for (int k = 0; k < nsizes - 1 && bench_selected("rod: cantilever"); ++k) {
        bench_result runs[16];
        int r = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = strip(sizes[k], false), ++r;
        bench_report("rod: cantilever", sizes[k], runs, r);
    }
    bench_linkages(reps, quick);
    if (!quick) bench_analysis(reps);
    if (!quick) bench_states(reps);
    bench_planarize(reps);
    bench_optimize(quick);
    bench_kit(quick);
    return 0;
}
