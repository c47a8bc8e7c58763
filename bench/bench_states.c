/* Multistability benchmark: the stable-state search of `cshell states` (cshell/states.h, thesis
 * §3.9, Fig. 3.20) on the example design examples/designs/lattice_rbf.json at 75 deg in 40 output
 * steps with its 3 softest modes pushed and the default path angle (halfway, 82.5 deg): three
 * deployments, a Newton solve per push at 75 deg and at 82.5 deg, the continuations to 75 deg of
 * the new states found there, and a stability check per end state. */
#include <stdio.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"

static bench_result search(cs_linkage *lk, int *nstates)
{
    bench_result r;
    memset(&r, 0, sizeof r);
    cs_states_def d = cs_states_def_default();
    d.angle = 75 * CS_PI / 180, d.modes = 3;
    cs_states_result res;
    cs_error err;
    r.status = cs_linkage_states(lk, &d, &res, &err);
    r.nvars = cs_linkage_nvars(lk);
    if (r.status != CS_OK) {
        fprintf(stderr, "bench: states: %s\n", err.message);
        return r;
    }
    const cs_states_work *w = &res.work;
    r.total = w->seconds, r.factor = w->seconds_factor, r.assembly = w->seconds_assembly;
    r.iterations = (int)w->iterations, r.factorizations = w->factorizations;
    *nstates = res.nstates;
    cs_states_result_free(&res);
    return r;
}

void bench_states(int reps)
{
    if (!bench_selected("states: lattice_rbf")) return;
    const char *path = "examples/designs/lattice_rbf.json";
    cs_error err;
    cs_linkage_file *f = cs_design_or_linkage_load(path, &err);
    cs_linkage *lk = f ? cs_linkage_file_create(f, &err) : NULL;
    if (!lk) {
        fprintf(stderr, "bench: %s: %s\n", path, err.message);
    } else {
        bench_result runs[16];
        int r = 0, n = 0;
        while (bench_reps_left(runs, r, reps)) runs[r] = search(lk, &n), ++r;
        bench_report("states: lattice_rbf 75deg", cs_linkage_njoints(lk), runs, r);
        printf("  (%d stable states; the 'other' share includes the eigen-solves)\n", n);
    }
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
}
