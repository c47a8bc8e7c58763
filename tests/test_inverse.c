/* Tests of inverse design's library side (docs/inverse.md): surfaces given as meshes with a uv chart
 * (interpolation, derivatives against central differences, points outside the chart, refused
 * meshes), and the round trip of the planarization: a surface fitted to the deployed joints of a
 * known design is flattened, and the flat layout, written as a design and deployed, lies on it. */
#include <string.h>

#include "cshell/cshell.h"
#include "test_util.h"

enum { ROUND_TRIP_ITERATIONS = 60 };

static cs_surface *dome(double height)
{
    cs_surface_shape_def d = cs_surface_shape_def_default(CS_SURFACE_DOME);
    d.height = height, d.control_points = 8, d.samples = 24;
    cs_error err;
    cs_surface *s = cs_surface_shape(&d, NULL, &err);
    if (!s) fail_msg("shape: %s", err.message);
    return s;
}

/* The chart of the exact saddle's 16 × 16 mesh: the mesh's vertices exactly, the patch within the
 * linear interpolation error, the triangle's derivatives (central differences inside a triangle),
 * zero second derivatives, the mesh's area and bounding box. */
static void inverse_chart_interpolates_the_mesh(void **state)
{
    (void)state;
    cs_error err;
    cs_surface_shape_def sd = cs_surface_shape_def_default(CS_SURFACE_SADDLE);
    cs_surface *s = cs_surface_shape(&sd, NULL, &err);
    assert_non_null(s);
    const int64_t n = 16;
    cs_trimesh *m = cs_surface_mesh(s, n, n, &err);
    assert_non_null(m);
    cs_surface *c = cs_surface_from_mesh(m, "saddle mesh", &err);
    if (!c) fail_msg("%s", err.message);
    assert_true(cs_surface_is_chart(c) && !cs_surface_is_chart(s));
    assert_int_equal(cs_surface_degree(c, 0), 0);
    double vmax = 0, imax = 0, dmax = 0;
    for (int64_t j = 0; j <= n; ++j)
        for (int64_t i = 0; i <= n; ++i) {
            double a[3], b[3];
            cs_surface_position(s, (double)i / (double)n, (double)j / (double)n, a);
            cs_surface_position(c, (double)i / (double)n, (double)j / (double)n, b);
            for (int k = 0; k < 3; ++k) vmax = fmax(vmax, fabs(a[k] - b[k]));
        }
    cs_test_rng rng = {7};
    for (int t = 0; t < 200; ++t) {
        /* a point well inside one triangle of a cell (below its diagonal: u' > v' + 0.1) */
        double ci = floor(cs_test_uniform(&rng, 0, (double)n)), cj = floor(cs_test_uniform(&rng, 0, (double)n));
        double fv = cs_test_uniform(&rng, 0.05, 0.45), fu = cs_test_uniform(&rng, fv + 0.1, 0.95);
        double u = (ci + fu) / (double)n, v = (cj + fv) / (double)n, h = 1e-6;
        cs_surface_point p, q;
        cs_surface_eval(c, u, v, &p);
        cs_surface_eval(s, u, v, &q);
        for (int k = 0; k < 3; ++k) imax = fmax(imax, fabs(p.S[k] - q.S[k]));
        double pu[3], mu[3], pv[3], mv[3];
        cs_surface_position(c, u + h, v, pu), cs_surface_position(c, u - h, v, mu);
        cs_surface_position(c, u, v + h, pv), cs_surface_position(c, u, v - h, mv);
        for (int k = 0; k < 3; ++k) {
            double fdu = (pu[k] - mu[k]) / (2 * h), fdv = (pv[k] - mv[k]) / (2 * h);
            dmax = fmax(dmax, fmax(fabs(fdu - p.Su[k]), fabs(fdv - p.Sv[k])) / fmax(1, fmax(fabs(p.Su[k]), fabs(p.Sv[k]))));
            assert_true(p.Suu[k] == 0 && p.Suv[k] == 0 && p.Svv[k] == 0);
        }
    }
    /* the saddle z = h((2u−1)² − (2v−1)²), h = 0.25: |z_uu| = |z_vv| = 2, the linear interpolation
     * error on a cell of side 1/16 is at most 2 · 2 (1/16)² / 8 ≈ 0.002 */
    printf("    chart: vertices %.2e, inside %.2e (bound 2.0e-03), derivatives against central differences %.2e\n", vmax,
           imax, dmax);
    assert_true(vmax < 1e-14);
    assert_true(imax < 2.0e-3 && imax > 1e-5);
    assert_true(dmax < 1e-7);
    assert_true(fabs(cs_surface_area(c) - cs_trimesh_area(m)) < 1e-14 * cs_trimesh_area(m));
    double lo[3], hi[3], mlo[3], mhi[3];
    cs_surface_bbox(c, lo, hi);
    cs_trimesh_bbox(m, mlo, mhi);
    for (int k = 0; k < 3; ++k) assert_true(lo[k] == mlo[k] && hi[k] == mhi[k]);
    double nrm[3];
    assert_true(cs_surface_normal(c, 0.3, 0.6, nrm));
    assert_null(cs_surface_format_text(c, "x", NULL, &err));
    assert_non_null(strstr(err.message, "a mesh chart has no B-spline form"));
    cs_surface_destroy(&c);
    cs_trimesh_destroy(&m);
    cs_surface_destroy(&s);
}

/* A chart that covers half the square (one triangle): points outside take the nearest point of
 * the chart; texture coordinates are scaled to the unit square; meshes without vt are refused. */
static void inverse_chart_outside_and_refused(void **state)
{
    (void)state;
    cs_error err;
    const double x[9] = {0, 0, 0, 2, 0, 0, 0, 2, 1}, uv[6] = {1, 1, 3, 1, 1, 3};
    const int64_t tri[3] = {0, 1, 2};
    cs_trimesh_def d = cs_trimesh_def_default();
    d.nvertices = 3, d.vertices = x, d.ntriangles = 1, d.triangles = tri, d.uvs = uv;
    cs_trimesh *m = cs_trimesh_create(&d, &err);
    assert_non_null(m);
    cs_surface *c = cs_surface_from_mesh(m, "half", &err);
    assert_non_null(c);
    double p[3];
    cs_surface_position(c, 0.25, 0.5, p); /* inside: S = (2u, 2v, v) */
    assert_true(fabs(p[0] - 0.5) < 1e-15 && fabs(p[1] - 1) < 1e-15 && fabs(p[2] - 0.5) < 1e-15);
    cs_surface_position(c, 1, 1, p); /* outside: the nearest uv point (0.5, 0.5) */
    assert_true(fabs(p[0] - 1) < 1e-15 && fabs(p[1] - 1) < 1e-15 && fabs(p[2] - 0.5) < 1e-15);
    cs_surface_destroy(&c);
    cs_trimesh_destroy(&m);
    d.uvs = NULL;
    m = cs_trimesh_create(&d, &err);
    assert_null(cs_surface_from_mesh(m, "plain.obj", &err));
    assert_string_equal(err.message, "plain.obj: the mesh has no texture coordinates (vt): a mesh surface needs its uv chart");
    cs_trimesh_destroy(&m);
    const double flat[6] = {0, 0, 1, 0, 2, 0};
    d.uvs = flat;
    m = cs_trimesh_create(&d, &err);
    assert_null(cs_surface_from_mesh(m, "flat.obj", &err));
    assert_non_null(strstr(err.message, "flat.obj: the texture coordinates (vt) span no area"));
    cs_trimesh_destroy(&m);
}

/* The largest |uv - the mesh's own uv| of the square chart of a patch's uv-grid mesh, and whether
 * every triangle keeps its orientation in uv. */
static double square_chart_gap(const cs_surface *s, int64_t cells, bool *oriented)
{
    cs_error err;
    cs_trimesh *m = cs_surface_mesh(s, cells, cells, &err);
    assert_non_null(m);
    int64_t nv = cs_trimesh_nvertices(m), nt = cs_trimesh_ntriangles(m);
    const int64_t *tri = cs_trimesh_triangles(m);
    const double *ref = cs_trimesh_uvs(m);
    double *uv = cs_malloc(sizeof(double) * 2 * (size_t)nv), gap = 0;
    assert_int_equal(cs_mesh_square_chart(nv, cs_trimesh_vertices(m), nt, tri, uv, &err), CS_OK);
    for (int64_t k = 0; k < 2 * nv; ++k) gap = fmax(gap, fabs(uv[k] - ref[k]));
    *oriented = true;
    for (int64_t t = 0; t < nt; ++t) {
        const double *a = uv + 2 * tri[3 * t], *b = uv + 2 * tri[3 * t + 1], *c = uv + 2 * tri[3 * t + 2];
        const double *ra = ref + 2 * tri[3 * t], *rb = ref + 2 * tri[3 * t + 1], *rc = ref + 2 * tri[3 * t + 2];
        double det = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        double rdet = (rb[0] - ra[0]) * (rc[1] - ra[1]) - (rb[1] - ra[1]) * (rc[0] - ra[0]);
        if (!(det * rdet > 0)) *oriented = false;
    }
    cs_free(uv);
    cs_trimesh_destroy(&m);
    return gap;
}

/* The harmonic chart of a mesh without texture coordinates (cs_mesh_square_chart): on a flat
 * square grid it is the grid's own uv to round-off (cotangent weights reproduce linear functions,
 * Pinkall & Polthier 1993); on the dome (a curved disk) it keeps every triangle's orientation
 * (one-to-one) and stays near the patch's parameters; a mesh that is not a disk is refused. */
static void inverse_square_chart(void **state)
{
    (void)state;
    cs_error err;
    const double knots[4] = {0, 0, 1, 1}, corners[12] = {0, 0, 0, 2, 0, 0, 0, 2, 0, 2, 2, 0};
    cs_surface_def sd = cs_surface_def_default(); /* a flat square: the bilinear patch of its corners */
    sd.degree[0] = sd.degree[1] = 1, sd.ncontrol[0] = sd.ncontrol[1] = 2;
    sd.knots[0] = sd.knots[1] = knots, sd.points = corners;
    cs_surface *flat = cs_surface_create(&sd, &err);
    if (!flat) fail_msg("flat: %s", err.message);
    bool oriented;
    double g = square_chart_gap(flat, 8, &oriented);
    printf("    flat 8 x 8 grid: |uv - grid uv| <= %.2e, oriented %d\n", g, oriented);
    assert_true(oriented && g < 1e-13);
    cs_surface_destroy(&flat);
    cs_surface *d = dome(0.3);
    g = square_chart_gap(d, 16, &oriented);
    printf("    dome 16 x 16 grid: |uv - patch uv| <= %.3f, oriented %d\n", g, oriented);
    assert_true(oriented && g < 0.025);
    cs_surface_destroy(&d);
    const double x[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 0, 6, 5, 0, 5, 6, 0};
    const int64_t two[6] = {0, 1, 2, 3, 4, 5}; /* two separate triangles: two boundary loops */
    double uv[12];
    assert_int_equal(cs_mesh_square_chart(6, x, 2, two, uv, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "not a disk"));
}

static cs_rod_edge_props gfrp(void)
{
    cs_section_def sd = cs_section_def_default();
    sd.width = 0.010, sd.height = 0.0015;
    cs_error err;
    cs_section *sec = cs_section_create(&sd, &err);
    cs_rod_edge_props e = cs_rod_edge_props_from_section(cs_section_properties(sec), 26e9, 26e9 / 2.56, 1900);
    cs_section_destroy(&sec);
    return e;
}

/* Planarize s on a rows × cols grid of topology a, write the layout as a design (splines through
 * the flat joints), deploy it to the mean opening on the surface (upwards), or, with a mesh, run
 * `iterations` of design optimization towards it from there (as `cshell inverse` does); xyz gets
 * the deployed joints and uv their grid places (u, v) at the start, in the planarization's joint
 * order. */
static void flatten_and_deploy(const cs_surface *s, int64_t rows, int64_t cols, const cs_trimesh *mesh, int iterations,
                               double *xyz, double *uv)
{
    cs_error err;
    cs_planarize_def d = cs_planarize_def_default();
    d.rows = rows, d.cols = cols, d.props = gfrp();
    cs_planarize *p = cs_planarize_create(s, &d, &err);
    if (!p) fail_msg("planarize: %s", err.message);
    int64_t nj = cs_planarize_njoints(p), n = cs_planarize_nvars(p);
    double *x = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(x, cs_planarize_initial(p), sizeof(double) * (size_t)n);
    memcpy(uv, x + 2 * nj, sizeof(double) * 2 * (size_t)nj);
    cs_opt_def od = cs_planarize_opt_def_default();
    od.max_iterations = 400;
    cs_opt_report rep;
    assert_true(cs_planarize_solve(p, &od, x, &rep, &err) >= 0);
    cs_planarize_metrics met;
    assert_int_equal(cs_planarize_measure(p, x, &met, &err), CS_OK);
    cs_layout L;
    assert_int_equal(cs_planarize_layout(p, x, 1, &L, &err), CS_OK);
    cs_design_write_def w = cs_design_write_def_default();
    w.nnodes = L.nnodes, w.xy = L.xy, w.ncurves = L.ncurves, w.curves = L.curves;
    char *text = cs_design_file_format_text(&w, &err);
    assert_non_null(text);
    cs_design_file *f = cs_design_file_parse(text, "round trip", &err);
    if (!f) fail_msg("%s", err.message);
    cs_linkage_file *lf = cs_design_file_linkage(f, &err);
    cs_linkage *lk = lf ? cs_linkage_file_create(lf, &err) : NULL;
    if (!lk) fail_msg("%s", err.message);
    double *q = cs_malloc(sizeof(double) * (size_t)cs_linkage_nvars(lk));
    cs_design_optimizer *o = NULL;
    cs_target *t = NULL;
    const cs_linkage *dep = lk;
    if (mesh) {
        cs_target_def td = cs_target_def_default();
        td.length_scale = 1, td.njoints = cs_linkage_njoints(lk), td.mesh = mesh;
        t = cs_target_create(&td, &err);
        cs_joint_potential pot = cs_target_joint_potential(t);
        cs_design_optimize_def od2 = cs_design_optimize_def_default();
        od2.problem.deploy.perturbation = cs_linkage_file_perturbation(lf, 1);
        od2.optimizer.max_iterations = iterations, od2.hessian_products = false;
        o = cs_design_optimizer_create(cs_design_file_design(f), cs_design_file_q(f), lk, met.deployed_angle_mean, &pot,
                                       &od2, &err);
        if (!o) fail_msg("optimizer: %s", err.message);
        assert_true(cs_design_optimizer_run(o, &rep, &err) >= 0);
        cs_design_opt_eval ev;
        assert_int_equal(cs_design_optimizer_settle(o, &ev, &err), CS_OK);
        dep = cs_design_opt_linkage(cs_design_optimizer_problem(o));
    } else {
        cs_deploy_def dd = cs_deploy_def_default();
        dd.target_angle = met.deployed_angle_mean, dd.steps = 10, dd.perturbation = cs_linkage_file_perturbation(lf, 1);
        dd.branching = CS_DEPLOY_BRANCH_BUMP;
        memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)cs_linkage_nvars(lk));
        if (cs_linkage_deploy(lk, q, &dd, NULL, &err) != CS_OK) fail_msg("deploy: %s", err.message);
    }
    const cs_design *de = cs_design_file_design(f);
    assert_int_equal(cs_design_nnodes(de), nj);
    for (int64_t node = 0; node < nj; ++node) {
        int64_t j = cs_design_node_joint(de, node);
        assert_true(j >= 0);
        for (int c = 0; c < 3; ++c) xyz[3 * node + c] = cs_linkage_state(dep)[cs_linkage_joint_var(dep, j) + CS_LINKAGE_P + c];
    }
    cs_design_optimizer_destroy(&o);
    cs_target_destroy(&t);
    cs_free(q);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&lf);
    cs_design_file_destroy(&f);
    cs_free(text);
    cs_layout_free(&L);
    cs_free(x);
    cs_planarize_destroy(&p);
}

/* The round trip: the known design is the planarization of a dome on a 6 × 6 grid, deployed; a
 * bicubic patch fitted to its deployed joints (sample (i, j) the joint at grid place (i, j)) is
 * the target; its planarization, optimized towards it and deployed, lies on it. The distances are
 * measured to the fitted patch (meshed on 128 × 128 cells) relative to its bounding-box diagonal. */
static void inverse_round_trip(void **state)
{
    (void)state;
    const int64_t R = 6, C = 6, nj = R * C;
    cs_surface *s = dome(0.3);
    double xyz[3 * 36], uv[2 * 36], samples[3 * 36], xyz2[3 * 36], uv2[2 * 36];
    flatten_and_deploy(s, R, C, NULL, 0, xyz, uv);
    for (int64_t k = 0; k < nj; ++k) {
        int64_t i = (int64_t)lround(uv[2 * k] * (double)(C - 1)), j = (int64_t)lround(uv[2 * k + 1] * (double)(R - 1));
        assert_true(i >= 0 && i < C && j >= 0 && j < R);
        memcpy(samples + 3 * (j * C + i), xyz + 3 * k, sizeof(double) * 3);
    }
    cs_surface_fit_def fd = cs_surface_fit_def_default();
    fd.nsamples[0] = C, fd.nsamples[1] = R, fd.samples = samples, fd.ncontrol[0] = fd.ncontrol[1] = 5;
    cs_error err;
    double fit_err;
    cs_surface *target = cs_surface_fit(&fd, &fit_err, &err);
    if (!target) fail_msg("fit: %s", err.message);
    cs_trimesh *m = cs_surface_mesh(target, 128, 128, &err);
    assert_non_null(m);
    flatten_and_deploy(target, R, C, m, ROUND_TRIP_ITERATIONS, xyz2, uv2);
    double lo[3], hi[3];
    cs_trimesh_bbox(m, lo, hi);
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    double dmax = 0, dsum = 0, kmax = 0;
    for (int64_t k = 0; k < nj; ++k) {
        cs_trimesh_hit hit;
        assert_int_equal(cs_trimesh_closest(m, xyz2 + 3 * k, &hit, &err), CS_OK);
        dmax = fmax(dmax, sqrt(hit.sqdist)), dsum += hit.sqdist;
        assert_int_equal(cs_trimesh_closest(m, xyz + 3 * k, &hit, &err), CS_OK);
        kmax = fmax(kmax, sqrt(hit.sqdist));
    }
    double rms = sqrt(dsum / (double)nj);
    printf("    round trip: fit error %.2f %%, known deployment max %.2f %%; flattened and deployed: max %.2f %%, rms %.2f %% "
           "of the diagonal %.3f m\n", 100 * fit_err / diag, 100 * kmax / diag, 100 * dmax / diag, 100 * rms / diag, diag);
    /* measured: the known design lies within 0.25 % of the fit; the flattened one deploys to 7.4 %
     * max, 2.8 % rms before optimization, 4.5 % and 1.6 % after 20 iterations, 2.98 % and 1.12 %
     * after 60 */
    assert_true(dmax < 0.035 * diag);
    assert_true(rms < 0.013 * diag);
    assert_true(kmax < 0.004 * diag);
    cs_trimesh_destroy(&m);
    cs_surface_destroy(&target);
    cs_surface_destroy(&s);
}

int test_inverse_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(inverse_chart_interpolates_the_mesh),
        cmocka_unit_test(inverse_chart_outside_and_refused),
        cmocka_unit_test(inverse_square_chart),
        cmocka_unit_test(inverse_round_trip),
    };
    return cmocka_run_group_tests_name("inverse", tests, NULL, NULL);
}
