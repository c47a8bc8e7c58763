/* Tests of the planarization (thesis §3.6, Appendix A.5): the grid topologies, the initialization,
 * every term's gradient and the constraint's Jacobian against central differences (E_eq through
 * θ* and its adjoint), the solve on a dome and a saddle, the layout, refused options. */
#include <string.h>

#include "cshell/flatten.h"
#include "cshell/planarize.h"
#include "cshell/surface_shape.h"
#include "test_alloc.h"
#include "test_util.h"

/* GFRP beams 10 mm × 1.5 mm (the design files' default). */
static cs_rod_edge_props beam_props(void)
{
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.010, sd.height = 0.0015;
    cs_error err;
    cs_section *sec = cs_section_create(&sd, &err);
    if (!sec) fail_msg("section: %s", err.message);
    cs_rod_edge_props e = cs_rod_edge_props_from_section(cs_section_properties(sec), 26e9, 26e9 / 2.56, 1900);
    cs_section_destroy(&sec);
    return e;
}

static cs_surface *shape(cs_surface_kind kind, double height)
{
    cs_surface_shape_def d = cs_surface_shape_def_default(kind);
    d.height = height, d.control_points = 8, d.samples = 24;
    cs_error err;
    cs_surface *s = cs_surface_shape(&d, NULL, &err);
    if (!s) fail_msg("shape: %s", err.message);
    return s;
}

static cs_planarize *make(const cs_surface *s, cs_plan_topology t, int64_t rows, int64_t cols)
{
    cs_planarize_def d = cs_planarize_def_default();
    d.topology = t, d.rows = rows, d.cols = cols, d.props = beam_props();
    cs_error err;
    cs_planarize *p = cs_planarize_create(s, &d, &err);
    if (!p) fail_msg("cs_planarize_create: %s", err.message);
    return p;
}

static double cross2(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Both topologies: counts, families (A first), counter-clockwise quadrilaterals in uv and in the
 * flat initialization, the boundary, the sheared flat grid with the mean deployed edge lengths. */
static void planarize_grid_and_initialization(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.3);
    static const struct {
        cs_plan_topology t;
        int64_t rows, cols, nj, nc, ne, nq, nbnd;
    } cases[] = {{CS_PLAN_ISOLINES, 10, 10, 100, 20, 180, 81, 36}, {CS_PLAN_ISOLINES, 4, 6, 24, 10, 38, 15, 16},
                 {CS_PLAN_DIAGONAL, 9, 9, 41, 14, 64, 24, 16}, {CS_PLAN_DIAGONAL, 7, 10, 35, 14, 54, 20, 0}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        cs_planarize *p = make(s, cases[k].t, cases[k].rows, cases[k].cols);
        int64_t nj = cs_planarize_njoints(p), nb = 0;
        printf("    %s %lld x %lld: %lld joints, %lld curves, %lld edges, %lld quadrilaterals\n",
               cs_plan_topology_name(cases[k].t), (long long)cases[k].rows, (long long)cases[k].cols, (long long)nj,
               (long long)cs_planarize_ncurves(p), (long long)cs_planarize_nedges(p), (long long)cs_planarize_nquads(p));
        assert_int_equal(nj, cases[k].nj);
        assert_int_equal(cs_planarize_ncurves(p), cases[k].nc);
        assert_int_equal(cs_planarize_nedges(p), cases[k].ne);
        assert_int_equal(cs_planarize_nquads(p), cases[k].nq);
        assert_int_equal(cs_planarize_nvars(p), 4 * nj);
        for (int64_t j = 0; j < nj; ++j) nb += cs_planarize_boundary(p, j);
        if (cases[k].nbnd) assert_int_equal(nb, cases[k].nbnd);
        const double *x = cs_planarize_initial(p), *uv = x + 2 * nj;
        for (int64_t q = 0; q < cs_planarize_nquads(p); ++q) {
            const int64_t *o = cs_planarize_quads(p) + 4 * q;
            assert_true(cross2(uv + 2 * o[0], uv + 2 * o[1], uv + 2 * o[3]) > 0);
            assert_true(cross2(x + 2 * o[0], x + 2 * o[1], x + 2 * o[3]) > 0);
            assert_true(cross2(x + 2 * o[1], x + 2 * o[2], x + 2 * o[3]) > 0);
        }
        /* families: A first; per family, flat edges all of the mean deployed length, and the
         * two directions 60 degrees apart */
        double *dep = cs_malloc(sizeof(double) * 3 * (size_t)nj), sum[2] = {0, 0}, dir[2][2] = {{0, 0}, {0, 0}};
        int64_t cnt[2] = {0, 0};
        cs_planarize_deployed(p, x, dep);
        int last = 0;
        for (int64_t c = 0; c < cs_planarize_ncurves(p); ++c) {
            int64_t n;
            int f;
            const int64_t *nd = cs_planarize_curve(p, c, &n, &f);
            assert_true(f >= last);
            last = f;
            for (int64_t i = 0; i + 1 < n; ++i) {
                const double *a = dep + 3 * nd[i], *b = dep + 3 * nd[i + 1];
                sum[f] += sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
                ++cnt[f];
                dir[f][0] = x[2 * nd[i + 1]] - x[2 * nd[i]], dir[f][1] = x[2 * nd[i + 1] + 1] - x[2 * nd[i] + 1];
            }
        }
        for (int64_t c = 0; c < cs_planarize_ncurves(p); ++c) {
            int64_t n;
            int f;
            const int64_t *nd = cs_planarize_curve(p, c, &n, &f);
            for (int64_t i = 0; i + 1 < n; ++i) {
                double l = hypot(x[2 * nd[i + 1]] - x[2 * nd[i]], x[2 * nd[i + 1] + 1] - x[2 * nd[i] + 1]);
                assert_true(fabs(l - sum[f] / (double)cnt[f]) < 1e-12);
            }
        }
        double ang = atan2(dir[0][0] * dir[1][1] - dir[0][1] * dir[1][0], dir[0][0] * dir[1][0] + dir[0][1] * dir[1][1]);
        assert_true(fabs(ang - 60 * CS_DEG) < 1e-12);
        cs_free(dep);
        cs_planarize_destroy(&p);
    }
    cs_surface_destroy(&s);
}

/* A point near the initialization, moved at random (flat joints by 5 % of an edge, u, v by 2 % of
 * the grid spacing, kept inside [0, 1]). */
static void perturbed(const cs_planarize *p, cs_test_rng *rng, double *x)
{
    int64_t nj = cs_planarize_njoints(p);
    memcpy(x, cs_planarize_initial(p), sizeof(double) * 4 * (size_t)nj);
    double h = 0;
    for (int64_t k = 0; k < 2 * nj; ++k) h = fmax(h, fabs(x[k]));
    for (int64_t k = 0; k < 2 * nj; ++k) x[k] += cs_test_uniform(rng, -0.005, 0.005) * h;
    for (int64_t k = 2 * nj; k < 4 * nj; ++k) x[k] = fmin(fmax(x[k] + cs_test_uniform(rng, -0.002, 0.002), 1e-3), 1 - 1e-3);
}

/* The gradient of the terms selected by the weights against central differences (step h in every
 * variable), relative error over the flat and the surface variables separately. */
static void check_gradient(const cs_surface *s, cs_plan_topology t, const double w[4], const char *label, double tol)
{
    cs_planarize_def d = cs_planarize_def_default();
    d.topology = t, d.rows = 5, d.cols = 6, d.props = beam_props();
    d.w_len = w[0], d.w_alpha = w[1], d.w_eq = w[2], d.w_bnd = w[3];
    cs_error err;
    cs_planarize *p = cs_planarize_create(s, &d, &err);
    assert_non_null(p);
    int64_t n = cs_planarize_nvars(p), nj = cs_planarize_njoints(p);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *g = cs_malloc(sizeof(double) * (size_t)n);
    double *fd = cs_malloc(sizeof(double) * (size_t)n);
    cs_test_rng rng = {17};
    perturbed(p, &rng, x);
    cs_planarize_terms t0;
    assert_int_equal(cs_planarize_eval(p, x, &t0, g, &err), CS_OK);
    for (int64_t k = 0; k < n; ++k) {
        double h = k < 2 * nj ? 1e-6 : 1e-6, keep = x[k];
        cs_planarize_terms tp, tm;
        x[k] = keep + h;
        assert_int_equal(cs_planarize_eval(p, x, &tp, NULL, &err), CS_OK);
        x[k] = keep - h;
        assert_int_equal(cs_planarize_eval(p, x, &tm, NULL, &err), CS_OK);
        x[k] = keep;
        fd[k] = (tp.total - tm.total) / (2 * h);
    }
    char l[128];
    snprintf(l, sizeof l, "%s (%s): d/dc (flat), E = %.3e", label, cs_plan_topology_name(t), t0.total);
    CS_CHECK_REL(l, cs_test_rel_err(g, fd, (size_t)(2 * nj), 1e-300), tol);
    snprintf(l, sizeof l, "%s (%s): d/d(u, v)", label, cs_plan_topology_name(t));
    CS_CHECK_REL(l, cs_test_rel_err(g + 2 * nj, fd + 2 * nj, (size_t)(2 * nj), 1e-300), tol);
    cs_free(x), cs_free(g), cs_free(fd);
    cs_planarize_destroy(&p);
}

/* Each term alone and all together, both topologies, on a dome and a saddle. */
static void planarize_gradients_match_finite_differences(void **state)
{
    (void)state;
    cs_surface *dome = shape(CS_SURFACE_DOME, 0.3), *saddle = shape(CS_SURFACE_SADDLE, 0.2);
    cs_surface *vault = shape(CS_SURFACE_VAULT, 0.3);
    static const struct {
        double w[4];
        const char *label;
        double tol;
    } cases[] = {
        {{5e3, 0, 0, 0}, "E_len", 5e-10},  {{0, 5, 0, 0}, "E_alpha", 5e-10}, {{0, 0, 1e-2, 0}, "E_eq (adjoint through theta*)", 1e-9},
        {{0, 0, 0, 5}, "E_bnd", 1e-9},     {{5e3, 5, 1e-2, 5}, "E", 5e-10},
    };
    for (int t = 0; t < 2; ++t)
        for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k)
            check_gradient(k % 2 ? saddle : dome, (cs_plan_topology)t, cases[k].w, cases[k].label, cases[k].tol);
    /* the vault's isolines along its axis are straight lines: at the perturbed point the rods on
     * them are nearly straight, their θθ blocks nearly singular (a uniform turn of the frames costs
     * almost nothing) */
    check_gradient(vault, CS_PLAN_ISOLINES, cases[2].w, "E_eq on the vault", cases[2].tol);
    check_gradient(vault, CS_PLAN_ISOLINES, cases[4].w, "E on the vault", cases[4].tol);
    cs_surface_destroy(&vault);
    cs_surface_destroy(&dome);
    cs_surface_destroy(&saddle);
}

/* The constraints' Jacobian against central differences, away from the kinks of max and min. */
static void planarize_constraint_jacobian(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.3);
    for (int t = 0; t < 2; ++t) {
        cs_planarize *p = make(s, (cs_plan_topology)t, 6, 7);
        int64_t n = cs_planarize_nvars(p), m = cs_planarize_nquads(p);
        double *x = cs_malloc(sizeof(double) * (size_t)n), *c = cs_malloc(sizeof(double) * (size_t)m);
        double *J = cs_malloc(sizeof(double) * (size_t)(m * n)), *fd = cs_malloc(sizeof(double) * (size_t)(m * n));
        double *cp = cs_malloc(sizeof(double) * (size_t)m), *cm = cs_malloc(sizeof(double) * (size_t)m);
        cs_test_rng rng = {5};
        perturbed(p, &rng, x);
        cs_planarize_constraints(p, x, c, J);
        double cmin = INFINITY;
        for (int64_t q = 0; q < m; ++q) cmin = fmin(cmin, c[q]);
        for (int64_t k = 0; k < n; ++k) {
            double keep = x[k], h = 1e-7;
            x[k] = keep + h, cs_planarize_constraints(p, x, cp, NULL);
            x[k] = keep - h, cs_planarize_constraints(p, x, cm, NULL);
            x[k] = keep;
            for (int64_t q = 0; q < m; ++q) fd[q * n + k] = (cp[q] - cm[q]) / (2 * h);
        }
        char l[96];
        snprintf(l, sizeof l, "quadrilateral constraints (%s), min c = %.3f", cs_plan_topology_name((cs_plan_topology)t), cmin);
        CS_CHECK_REL(l, cs_test_rel_err(J, fd, (size_t)(m * n), 1e-300), 1e-9);
        assert_true(cmin > 0.3);
        /* a dart (concave at corner 3, pulled inside the triangle 1, 2, 4): valid, through the
         * triangulation along the diagonal 1-3 only */
        memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
        const int64_t *o0 = cs_planarize_quads(p);
        for (int i = 0; i < 2; ++i) x[2 * o0[2] + i] = x[2 * o0[0] + i] + 0.3 * (x[2 * o0[2] + i] - x[2 * o0[0] + i]);
        cs_planarize_constraints(p, x, c, NULL);
        printf("    dart: c = %.3f\n", c[0]);
        assert_true(c[0] > 0.05);
        /* a folded quadrilateral: corner 3 pulled across the diagonal 2-4 and beyond corner 1 */
        memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
        const int64_t *o = cs_planarize_quads(p);
        x[2 * o[2]] = 2 * x[2 * o[0]] - x[2 * o[2]], x[2 * o[2] + 1] = 2 * x[2 * o[0] + 1] - x[2 * o[2] + 1];
        cs_planarize_constraints(p, x, c, NULL);
        assert_true(c[0] < 0);
        cs_free(x), cs_free(c), cs_free(J), cs_free(fd), cs_free(cp), cs_free(cm);
        cs_planarize_destroy(&p);
    }
    cs_surface_destroy(&s);
}

/* The solve lowers the objective and the length deviations, keeps every quadrilateral valid and
 * the parameters in [0, 1]. */
static void planarize_solve_improves_the_layout(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.3);
    for (int t = 0; t < 2; ++t) {
        cs_planarize *p = make(s, (cs_plan_topology)t, 7, 7);
        int64_t n = cs_planarize_nvars(p), nj = cs_planarize_njoints(p);
        double *x = cs_malloc(sizeof(double) * (size_t)n);
        memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
        cs_planarize_metrics m0, m1;
        cs_planarize_terms t0, t1;
        cs_error err;
        assert_int_equal(cs_planarize_measure(p, x, &m0, &err), CS_OK);
        assert_int_equal(cs_planarize_eval(p, x, &t0, NULL, &err), CS_OK);
        cs_opt_def od = cs_opt_def_default();
        od.max_iterations = 300, od.ftol_rel = 1e-10;
        cs_opt_report rep;
        double t_start = cs_clock_seconds();
        cs_status st = cs_planarize_solve(p, &od, x, &rep, &err);
        double secs = cs_clock_seconds() - t_start;
        assert_true(st == CS_OK || st == CS_NOT_CONVERGED);
        assert_int_equal(cs_planarize_measure(p, x, &m1, &err), CS_OK);
        assert_int_equal(cs_planarize_eval(p, x, &t1, NULL, &err), CS_OK);
        printf("    %s 7 x 7: %s after %lld iterations (%lld evaluations, %.2f s): E %.4e -> %.4e (len %.3e, alpha %.3e, "
               "eq %.3e, bnd %.3e)\n", cs_plan_topology_name((cs_plan_topology)t), cs_opt_status_name(rep.status),
               (long long)rep.iterations, (long long)rep.evaluations, secs, t0.total, t1.total, t1.len, t1.alpha, t1.eq, t1.bnd);
        printf("      length deviation max %.2f%% -> %.2f%%, mean %.2f%% -> %.2f%%; force max %.3e -> %.3e N; flat angles "
               "[%.1f, %.1f] deg, deployed mean %.1f deg, min constraint %.3f\n", 100 * m0.length_dev_max,
               100 * m1.length_dev_max, 100 * m0.length_dev_mean, 100 * m1.length_dev_mean, m0.force_max, m1.force_max,
               m1.flat_angle_min / CS_DEG, m1.flat_angle_max / CS_DEG, m1.deployed_angle_mean / CS_DEG, m1.min_constraint);
        assert_true(rep.feasible && m1.min_constraint >= -1e-6);
        assert_true(t1.total < 0.5 * t0.total);
        assert_true(m1.length_dev_mean < 0.5 * m0.length_dev_mean);
        for (int64_t k = 2 * nj; k < n; ++k) assert_true(x[k] >= 0 && x[k] <= 1);
        cs_free(x);
        cs_planarize_destroy(&p);
    }
    cs_surface_destroy(&s);
}

typedef struct watch {
    int64_t calls, stop_after;
    double last_f;
} watch;

static bool watch_iteration(void *ctx, const cs_opt_iteration *it)
{
    watch *w = ctx;
    ++w->calls, w->last_f = it->f;
    assert_int_equal(it->iteration, w->calls);
    return w->calls < w->stop_after;
}

/* The watched solve reports every iteration and stops when told: CS_OPT_STOPPED after exactly
 * that many iterations, the point returned feasible and below the start's objective. */
static void planarize_solve_watched_stops(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.3);
    cs_planarize *p = make(s, CS_PLAN_ISOLINES, 6, 6);
    int64_t n = cs_planarize_nvars(p);
    double *x = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
    cs_planarize_terms t0, t1;
    cs_error err;
    assert_int_equal(cs_planarize_eval(p, x, &t0, NULL, &err), CS_OK);
    watch w = {0, 4, NAN};
    cs_opt_report rep;
    cs_status st = cs_planarize_solve_watched(p, NULL, watch_iteration, &w, x, &rep, &err);
    assert_int_equal(st, CS_NOT_CONVERGED);
    assert_int_equal(rep.status, CS_OPT_STOPPED);
    assert_int_equal(w.calls, 4);
    assert_int_equal(rep.iterations, 4);
    assert_int_equal(cs_planarize_eval(p, x, &t1, NULL, &err), CS_OK);
    printf("    stopped after %lld iterations: E %.6e -> %.6e (last reported %.6e)\n", (long long)rep.iterations, t0.total,
           t1.total, w.last_f);
    assert_true(t1.total < t0.total && rep.feasible);
    cs_free(x);
    cs_planarize_destroy(&p);
    cs_surface_destroy(&s);
}

/* The layout: the curves and the flat joints centred; it builds a valid design. */
static void planarize_layout_is_a_design(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_SADDLE, 0.2);
    cs_planarize *p = make(s, CS_PLAN_DIAGONAL, 7, 7);
    cs_layout L;
    cs_error err;
    assert_int_equal(cs_planarize_layout(p, cs_planarize_initial(p), 1, &L, &err), CS_OK);
    assert_int_equal(L.nnodes, cs_planarize_njoints(p));
    assert_int_equal(L.ncurves, cs_planarize_ncurves(p));
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
    for (int64_t j = 0; j < L.nnodes; ++j)
        for (int k = 0; k < 2; ++k) lo[k] = fmin(lo[k], L.xy[2 * j + k]), hi[k] = fmax(hi[k], L.xy[2 * j + k]);
    assert_true(fabs(lo[0] + hi[0]) < 1e-12 && fabs(lo[1] + hi[1]) < 1e-12);
    cs_design_def dd = cs_layout_design_def(&L, NULL);
    cs_design *d = cs_design_create(&dd, &err);
    if (!d) fail_msg("design: %s", err.message);
    assert_int_equal(cs_design_njoints(d), cs_planarize_njoints(p) - 4); /* the four corners are free ends */
    cs_design_destroy(&d);
    cs_layout_free(&L);
    assert_int_equal(cs_planarize_layout(p, cs_planarize_initial(p), -1, &L, &err), CS_ERR_INVALID);
    cs_planarize_destroy(&p);
    cs_surface_destroy(&s);
}

static void count_line(void *ctx, const char *line)
{
    ++*(int *)ctx;
    printf("      | %s\n", line);
}

static bool stop_at_seventh(void *ctx, const cs_opt_iteration *it)
{
    int *seen = ctx;
    ++*seen;
    return it->iteration < 7;
}

/* cs_flatten (cshell/flatten.h): the stages of the planarization in one call: its final terms are
 * those of the layout it returns, the layout has the planarization's joints, the verdict is empty
 * exactly when both checks hold; bad beams stop it at the setup, naming the surface. */
static void planarize_flatten_stage(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.3);
    cs_flatten_def d = cs_flatten_def_default();
    d.plan.rows = d.plan.cols = 5, d.opt.max_iterations = 40, d.name = "dome";
    int lines = 0;
    d.log = count_line, d.log_ctx = &lines;
    cs_flatten_result r;
    cs_error err;
    assert_int_equal(cs_flatten(s, &d, &r, &err), CS_OK);
    assert_int_equal(r.stage, CS_FLATTEN_DONE);
    assert_int_equal(lines, 4);
    cs_planarize_terms t;
    assert_int_equal(cs_planarize_eval(r.p, r.x, &t, NULL, &err), CS_OK);
    assert_true(t.total == r.t1.total && r.t1.total < r.t0.total);
    assert_true(r.has_layout && r.layout.nnodes == cs_planarize_njoints(r.p));
    assert_int_equal(r.angles.nbins, CS_FLATTEN_BINS);
    assert_true((r.verdict[0] == '\0') == (r.lengths_kept && r.angles_inside));
    printf("    length deviation %.3f %% -> %.3f %%, verdict '%s'\n", 100 * r.m0.length_dev_max,
           100 * r.m1.length_dev_max, r.verdict);
    cs_flatten_result_free(&r);
    assert_null(r.x);
    /* the iteration hook sees every iteration and stops the solve at the 7th: the later stages run on
     * the best layout so far */
    int seen = 0;
    d.on_iteration = stop_at_seventh, d.iteration_ctx = &seen;
    assert_int_equal(cs_flatten(s, &d, &r, &err), CS_OK);
    printf("    stopped: %d iterations seen, %lld done, status %s\n", seen, (long long)r.rep.iterations,
           cs_opt_status_name(r.rep.status));
    assert_int_equal(seen, 7);
    assert_int_equal(r.rep.status, CS_OPT_STOPPED);
    assert_int_equal(r.stage, CS_FLATTEN_DONE);
    assert_true(r.has_layout && r.t1.total < r.t0.total);
    cs_flatten_result_free(&r);
    d.on_iteration = NULL;
    d.young = -1;
    assert_int_equal(cs_flatten(s, &d, &r, &err), CS_ERR_INVALID);
    assert_int_equal(r.stage, CS_FLATTEN_SETUP);
    printf("    %s\n", err.message);
    assert_true(strncmp(err.message, "dome: ", 6) == 0);
    cs_flatten_result_free(&r);
    cs_surface_destroy(&s);
}

/* Refused options, each with its message; the evaluation allocates nothing. */
static void planarize_options_are_checked(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.3);
    cs_error err;
    cs_planarize_def d = cs_planarize_def_default();
    assert_null(cs_planarize_create(s, &d, &err));
    assert_string_equal(err.message, "planarize: the beam properties (EA, B, GJ) must be set, positive and finite");
    d.props = beam_props();
    d.rows = 1;
    assert_null(cs_planarize_create(s, &d, &err));
    assert_string_equal(err.message, "planarize: rows 1, cols 10: each must be in 2..200 for topology a");
    d.rows = 10, d.topology = CS_PLAN_DIAGONAL, d.cols = 2;
    assert_null(cs_planarize_create(s, &d, &err));
    assert_string_equal(err.message, "planarize: rows 10, cols 2: each must be in 3..200 for topology b");
    d = cs_planarize_def_default(), d.props = beam_props(), d.shear_deg = 180;
    assert_null(cs_planarize_create(s, &d, &err));
    assert_string_equal(err.message, "planarize: shear angle 180 deg is outside (0, 180)");
    d.shear_deg = 60, d.w_eq = -1;
    assert_null(cs_planarize_create(s, &d, &err));
    d.w_eq = 1e-2;
    cs_plan_topology t;
    assert_true(cs_plan_topology_from_name("b", &t) && t == CS_PLAN_DIAGONAL);
    assert_false(cs_plan_topology_from_name("c", &t));
    cs_planarize *p = cs_planarize_create(s, &d, &err);
    int64_t n = cs_planarize_nvars(p);
    double *x = cs_malloc(sizeof(double) * (size_t)n), *g = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
    cs_alloc_stats a = cs_alloc_stats_get();
    assert_int_equal(cs_planarize_eval(p, x, NULL, g, &err), CS_OK);
    cs_planarize_metrics m;
    assert_int_equal(cs_planarize_measure(p, x, &m, &err), CS_OK);
    assert_int_equal(cs_alloc_stats_get().calls, a.calls);
    x[0] = NAN;
    assert_int_equal(cs_planarize_eval(p, x, NULL, g, &err), CS_ERR_INVALID);
    /* two flat joints on top of each other: the rod's rest length is 0, not evaluable */
    memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
    const int64_t *nd = cs_planarize_curve(p, 0, NULL, NULL);
    x[2 * nd[1]] = x[2 * nd[0]], x[2 * nd[1] + 1] = x[2 * nd[0] + 1];
    assert_int_equal(cs_planarize_eval(p, x, NULL, g, &err), CS_NOT_CONVERGED);
    printf("    refused: %s\n", err.message);
    cs_free(x), cs_free(g);
    cs_planarize_destroy(&p);
    /* out of memory at creation */
    cs_alloc_stats s0 = cs_alloc_stats_get();
    test_alloc_install();
    test_alloc_fail_at(0);
    p = cs_planarize_create(s, &d, &err);
    long calls = test_alloc_calls();
    cs_planarize_destroy(&p);
    for (long k = 1; k <= calls; ++k) {
        test_alloc_fail_at(k);
        p = cs_planarize_create(s, &d, &err);
        if (p && test_alloc_failed_shrink()) { /* a shrinking cs_realloc may be absorbed */
            cs_planarize_destroy(&p);
            continue;
        }
        if (p) fail_msg("allocation %ld of %ld failed, but the creation succeeded", k, calls);
        assert_int_equal(err.status, CS_ERR_NOMEM);
        assert_int_equal(cs_alloc_stats_get().blocks, s0.blocks);
    }
    test_alloc_uninstall();
    printf("    creation: %ld allocations, each failure reported\n", calls);
    cs_surface_destroy(&s);
}

int test_planarize_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(planarize_grid_and_initialization),
        cmocka_unit_test(planarize_gradients_match_finite_differences),
        cmocka_unit_test(planarize_constraint_jacobian),
        cmocka_unit_test(planarize_solve_improves_the_layout),
        cmocka_unit_test(planarize_solve_watched_stops),
        cmocka_unit_test(planarize_layout_is_a_design),
        cmocka_unit_test(planarize_flatten_stage),
        cmocka_unit_test(planarize_options_are_checked),
    };
    return cmocka_run_group_tests_name("planarize", tests, NULL, NULL);
}
