/* Planarization benchmark (thesis §3.6): a 10 × 10 grid along the isolines of a dome (the spherical
 * cap of examples/surfaces/dome.json: 1 m plan, 0.3 m high), the solve as `cshell flatten` runs it
 * by default (Newton–CG on the L-BFGS model, at most 1000 iterations); median time of the runs,
 * time per evaluation, the measures before and after (the goal: under 10 s). The thesis reports 1
 * to 10 minutes per planarization (Knitro, PyTorch). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"

static int compare(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

void bench_planarize(int reps)
{
    const char *name = "planarize: dome 10 x 10";
    if (!bench_selected(name)) return;
    cs_error err;
    cs_surface_shape_def sd = cs_surface_shape_def_default(CS_SURFACE_DOME);
    cs_surface *s = cs_surface_shape(&sd, NULL, &err);
    cs_section_def secd = cs_section_def_default();
    secd.width = 0.010, secd.height = 0.0015;
    cs_section *sec = s ? cs_section_create(&secd, &err) : NULL;
    if (!sec) {
        printf("%-22s failed: %s\n", name, err.message);
        cs_surface_destroy(&s);
        return;
    }
    cs_planarize_def d = cs_planarize_def_default();
    d.props = cs_rod_edge_props_from_section(cs_section_properties(sec), 26e9, 26e9 / 2.56, 1900);
    double secs[16];
    for (int r = 0; r < reps && r < 16; ++r) {
        double t0 = cs_clock_seconds();
        cs_planarize *p = cs_planarize_create(s, &d, &err);
        int64_t n = p ? cs_planarize_nvars(p) : 0;
        double *x = p ? malloc(sizeof(double) * (size_t)n) : NULL;
        if (!x) {
            printf("%-22s failed: %s\n", name, err.message);
            cs_planarize_destroy(&p);
            break;
        }
        memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
        cs_planarize_metrics m0, m1;
        cs_planarize_terms t0t, t1t;
        cs_planarize_eval(p, x, &t0t, NULL, &err);
        cs_planarize_measure(p, x, &m0, &err);
        cs_opt_report rep;
        cs_status st = cs_planarize_solve(p, NULL, x, &rep, &err);
        secs[r] = cs_clock_seconds() - t0;
        if (r == 0 && st >= 0 && cs_planarize_eval(p, x, &t1t, NULL, &err) == CS_OK &&
            cs_planarize_measure(p, x, &m1, &err) == CS_OK)
            printf("%-22s %9lld joints, %lld variables, %lld quadrilaterals: %s after %lld iterations (%lld evaluations, "
                   "%.2f ms each); E %.4g -> %.4g; length deviation max %.2f %% -> %.4f %%, mean %.2f %% -> %.4f %%; "
                   "residual force max %.4g -> %.4g N; flat opening angles %.1f .. %.1f deg\n",
                   name, (long long)cs_planarize_njoints(p), (long long)n, (long long)cs_planarize_nquads(p),
                   cs_opt_status_name(rep.status), (long long)rep.iterations, (long long)rep.evaluations,
                   1e3 * rep.seconds / (double)(rep.evaluations > 0 ? rep.evaluations : 1), t0t.total, t1t.total,
                   100 * m0.length_dev_max, 100 * m1.length_dev_max, 100 * m0.length_dev_mean, 100 * m1.length_dev_mean,
                   m0.force_max, m1.force_max, m1.flat_angle_min / CS_DEG, m1.flat_angle_max / CS_DEG);
        free(x);
        cs_planarize_destroy(&p);
        if (r == 0 && secs[0] > 60) reps = 1;
    }
    qsort(secs, (size_t)reps, sizeof(double), compare);
    printf("%-22s median %.2f s over %d run%s (creation, initial measures and solve)\n", "", secs[reps / 2], reps,
           reps == 1 ? "" : "s");
    cs_section_destroy(&sec);
    cs_surface_destroy(&s);
}
