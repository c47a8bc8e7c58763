/* Design-optimization benchmark: a 132-joint lattice design (10 edges per segment, k = 2) optimized
 * towards a surface (bench/data/target_132.obj: the quadric of its free deployment plus a bump), Newton–CG on the L-BFGS model as `cshell optimize` runs it by default;
 * total time, equilibrium solves, gradients, share of time per part (thesis Table 3.1 reports 3–16
 * minutes for 127-joint designs on 12 threads). */
#include <stdio.h>
#include <string.h>

#include "bench.h"
#include "cshell/cshell.h"

static void report_line(const char *name, const cs_opt_report *rep, const cs_design_optimize_stats *s, double J0,
                        double J, double seconds, int64_t newton, int64_t njoints)
{
    printf("%-22s %9lld joints: %s after %lld iterations, J %.4g -> %.4g (%.1f %%), %.1f s, %lld equilibrium solves "
           "(%lld Newton iterations, %lld failed trials), %lld gradients, %lld Hessian-vector products; time in "
           "evaluations %.0f %% (restoring the iterate %.0f %%, failed trials %.0f %%), products %.0f %%, optimizer %.0f %%\n",
           name, (long long)njoints, cs_opt_status_name(rep->status), (long long)rep->iterations, J0, J, 100 * J / J0,
           seconds, (long long)s->evaluations, (long long)newton, (long long)s->failed, (long long)s->gradients,
           (long long)s->hvps, 100 * s->seconds_eval / seconds, 100 * s->seconds_restore / seconds, 100 * s->seconds_failed / seconds,
           100 * s->seconds_hvp / seconds, 100 * (1 - (s->seconds_eval + s->seconds_hvp) / seconds));
}

void bench_optimize(bool quick)
{
    const char *name = "optimize: lattice fit";
    if (!bench_selected(name)) return;
    cs_error err;
    cs_design_file *f = cs_design_file_load("bench/data/lattice_132.json", &err);
    cs_trimesh *mesh = f ? cs_trimesh_load("bench/data/target_132.obj", NULL, &err) : NULL;
    cs_linkage_file *lf = mesh ? cs_design_file_linkage(f, &err) : NULL;
    cs_linkage *lk = lf ? cs_linkage_file_create(lf, &err) : NULL;
    cs_target *t = NULL;
    if (lk) {
        cs_target_def td = cs_target_def_default();
        td.length_scale = 1, td.njoints = cs_linkage_njoints(lk), td.mesh = mesh;
        t = cs_target_create(&td, &err);
    }
    cs_design_optimizer *o = NULL;
    if (t) {
        cs_joint_potential pot = cs_target_joint_potential(t);
        cs_design_optimize_def def = cs_design_optimize_def_default();
        def.hessian_products = false;
        def.problem.deploy.perturbation = 1e-3;
        def.optimizer.max_iterations = quick ? 10 : 300;
        def.optimizer.time_limit = 900;
        double t0 = cs_clock_seconds();
        o = cs_design_optimizer_create(cs_design_file_design(f), cs_design_file_q(f), lk, 75 * CS_DEG, &pot, &def, &err);
        if (o) {
            double start = cs_clock_seconds() - t0;
            cs_opt_report rep;
            cs_status st = cs_design_optimizer_run(o, &rep, &err);
            double secs = cs_clock_seconds() - t0;
            int64_t n;
            const cs_design_optimize_row *rows = cs_design_optimizer_history(o, &n);
            cs_design_optimize_stats s = cs_design_optimizer_stats(o);
            if (st >= 0) report_line(name, &rep, &s, rows[0].objective, rows[n - 1].objective, secs,
                                     rows[n - 1].newton_iterations, cs_linkage_njoints(lk));
            printf("%-22s (start deployment and first evaluation %.1f s of that)\n", "", start);
        }
    }
    if (!o) printf("%-22s failed: %s\n", name, err.message);
    cs_design_optimizer_destroy(&o);
    cs_target_destroy(&t);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&lf);
    cs_trimesh_destroy(&mesh);
    cs_design_file_destroy(&f);
}
