/* Orthogonal gridshells (cshell/kit_ortho.h): a flat patch's grid of straight lamellas is
 * stress-free and stays on its plane; on a barrel vault (an exact cylinder: circular arcs and
 * straight lines, no geodesic curvature, no twist) the rationalized lamellas are planar, so the
 * grid is stress-free too; on a dome the equilibrium stays close to the surface, closer on a finer
 * grid; the rest map with the corner turning about d1 against central differences; the two stages on
 * a grid (stage 1's gradient, both stages decreasing their objective); bad input. */
#include "test_util.h"

#include <string.h>

#include "cshell/kit.h"
#include "cshell/kit_ortho.h"
#include "cshell/kit_ortho_format.h"
#include "cshell/linkage.h"
#include "cshell/surface.h"
#include "cshell/surface_shape.h"
#include "kit_check.h"

/* A lamella of height h along d2 (the surface normal) and thickness t along d1, E = 10 GPa, ν = 0.3. */
static cs_rod_edge_props lamella(double h, double t)
{
    double E = 1e10, G = E / 2.6;
    cs_rod_edge_props p;
    memset(&p, 0, sizeof p);
    p.EA = E * h * t;
    p.B[0] = E * h * t * t * t / 12, p.B[1] = 0, p.B[2] = E * t * h * h * h / 12;
    p.GJ = G * h * t * t * t / 3 * (1 - 0.63 * t / h);
    p.rhoA = 600 * h * t;
    return p;
}

static cs_kit_ortho_def grid_def(int64_t nu, int64_t nv)
{
    cs_kit_ortho_def d = cs_kit_ortho_def_default();
    d.nu = nu, d.nv = nv;
    d.props = lamella(0.02, 0.003);
    return d;
}

static cs_kit_ortho *make_grid(const cs_surface *s, const cs_kit_ortho_def *d)
{
    cs_error err;
    cs_kit_ortho *o = cs_kit_ortho_create(s, d, &err);
    if (!o) fail_msg("cs_kit_ortho_create: %s", err.message);
    return o;
}

/* A flat sheared patch: S = P00 + u (P10 − P00) + v (P01 − P00), tilted out of z = 0. */
static cs_surface *flat_patch(void)
{
    static const double knots[4] = {0, 0, 1, 1};
    const double pts[12] = {0, 0, 0, 1.2, 0.1, 0.2, 0.3, 0.9, 0.1, 1.5, 1.0, 0.3};
    cs_surface_def sd = cs_surface_def_default();
    sd.degree[0] = sd.degree[1] = 1;
    sd.ncontrol[0] = sd.ncontrol[1] = 2;
    sd.knots[0] = sd.knots[1] = knots;
    sd.points = pts;
    cs_error err;
    cs_surface *s = cs_surface_create(&sd, &err);
    if (!s) fail_msg("flat patch: %s", err.message);
    return s;
}

static cs_surface *shape(cs_surface_kind kind, double height)
{
    cs_surface_shape_def sd = cs_surface_shape_def_default(kind);
    sd.height = height;
    cs_error err;
    cs_surface *s = cs_surface_shape(&sd, NULL, &err);
    if (!s) fail_msg("shape: %s", err.message);
    return s;
}

static void print_eval(const char *label, const cs_kit_ortho_eval *ev)
{
    printf("    %s: E %.3e Y V0, |g| %.3e, joints to S rms %.3e max %.3e of l0, vertices max %.3e (%d its)\n", label,
           ev->energy_rel, ev->residual, ev->rms_deviation, ev->max_deviation, ev->max_vertex_deviation,
           ev->iterations);
}

static cs_kit_ortho_eval solved(cs_kit_ortho *o)
{
    cs_error err;
    cs_kit_ortho_eval ev;
    cs_newton_report rep;
    cs_status st = cs_kit_ortho_solve(o, &rep, &ev, &err);
    if (st != CS_OK) fail_msg("solve: status %d: %s", (int)st, err.message);
    assert_true(rep.stable);
    return ev;
}

static double energy_scale(cs_kit_ortho *o) { return cs_linkage_stiffness_volume(cs_kit_rational_linkage(cs_kit_ortho_rational(o))); }

/* A flat sheared patch (straight isolines crossing at about 70 degrees): every corner angle 0, the
 * layout stress-free; knocked off its plane (joints moved along the normal by up to 1e-3 l0) the
 * grid returns to the plane, stress-free. */
static void kit_ortho_flat_patch_is_stress_free(void **state)
{
    (void)state;
    cs_surface *s = flat_patch();
    cs_kit_ortho_def d = grid_def(5, 4);
    cs_kit_ortho *o = make_grid(s, &d);
    cs_kit_rational *r = cs_kit_ortho_rational(o);
    const cs_kit_element *el = cs_kit_rational_elements(r);
    const double *q0 = cs_kit_rational_q0(r);
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        if (el[i].kind == CS_KIT_ANGULAR) assert_true(fabs(q0[el[i].var]) < 1e-12);
    assert_int_equal(cs_kit_ortho_fallbacks(o), 0);
    cs_error err;
    cs_kit_ortho_eval ev0;
    assert_int_equal(cs_kit_ortho_measure(o, &ev0, &err), CS_OK);
    print_eval("layout", &ev0);
    assert_true(ev0.energy_rel < 1e-26 && ev0.max_vertex_deviation < 1e-14);
    cs_linkage *lk = cs_kit_rational_linkage(r);
    const cs_linkage_def *lay = cs_kit_ortho_layout(o);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_test_rng rng = {11};
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        double dz = cs_test_uniform(&rng, -1e-3, 1e-3) * ev0.length;
        for (int c = 0; c < 3; ++c) q[cs_linkage_joint_var(lk, j) + c] += dz * lay->joint_normals[3 * j + c];
    }
    assert_int_equal(cs_linkage_set_state(lk, q, &err), CS_OK);
    cs_kit_ortho_eval ev1;
    assert_int_equal(cs_kit_ortho_measure(o, &ev1, &err), CS_OK);
    print_eval("knocked off the plane", &ev1);
    assert_true(ev1.energy_rel > 1e-12);
    cs_kit_ortho_eval ev = solved(o);
    print_eval("equilibrium", &ev);
    CS_CHECK_REL("equilibrium energy (of Y V0)", ev.energy_rel, 1e-24);
    CS_CHECK_REL("largest vertex distance to the plane (of l0)", ev.max_vertex_deviation, 1e-10);
    cs_free(q);
    cs_kit_ortho_destroy(&o);
    cs_surface_destroy(&s);
}

/* The barrel vault (cs_surface_shape: exact rational arcs across, straight along its axis): its
 * isolines are circles and lines without geodesic curvature or twist, the corners are where the
 * arcs' tangents meet, so the lamellas are planar polygons with nonzero corner angles and the
 * assembled grid is stress-free, joints on S. */
static void kit_ortho_vault_is_stress_free(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_VAULT, 0.3);
    cs_kit_ortho_def d = grid_def(6, 5);
    cs_kit_ortho *o = make_grid(s, &d);
    cs_kit_rational *r = cs_kit_ortho_rational(o);
    const cs_kit_element *el = cs_kit_rational_elements(r);
    const double *q0 = cs_kit_rational_q0(r);
    double amax = 0;
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        if (el[i].kind == CS_KIT_ANGULAR) amax = fmax(amax, fabs(q0[el[i].var]));
    printf("    largest corner angle %.4f rad, %lld fallbacks\n", amax, (long long)cs_kit_ortho_fallbacks(o));
    assert_true(amax > 0.2);
    assert_int_equal(cs_kit_ortho_fallbacks(o), 0);
    cs_kit_ortho_eval ev = solved(o);
    print_eval("equilibrium", &ev);
    CS_CHECK_REL("assembled energy (of Y V0)", ev.energy_rel, 1e-26);
    CS_CHECK_REL("largest joint distance to S (of l0)", ev.max_deviation, 1e-12);
    /* The corners stay at their rest angles. */
    double bend = 0;
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        if (el[i].kind == CS_KIT_ANGULAR)
            bend = fmax(bend, fabs(cs_kit_rational_corner_angle(r, el[i].segment) - fabs(q0[el[i].var])));
    CS_CHECK_REL("corner angles vs rest (rad)", bend, 1e-12);
    cs_kit_ortho_destroy(&o);
    cs_surface_destroy(&s);
}

/* A dome (spherical cap, geodesically curved isolines): the equilibrium is pre-stressed, its joints
 * near S, nearer on finer grids (isolines 4, 6, 8 per direction). */
static void kit_ortho_dome_deviation_decreases_with_refinement(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.25);
    int64_t n[3] = {4, 6, 8};
    double rms[3], mx[3], vx[3];
    for (int k = 0; k < 3; ++k) {
        cs_kit_ortho_def d = grid_def(n[k], n[k]);
        cs_kit_ortho *o = make_grid(s, &d);
        printf("    %lld x %lld isolines:\n", (long long)n[k], (long long)n[k]);
        cs_kit_ortho_eval ev = solved(o);
        print_eval("equilibrium", &ev);
        double fscale = energy_scale(o) / ev.length;
        assert_true(ev.residual < 1e-9 * fscale);
        assert_true(ev.energy_rel > 1e-9 && ev.energy_rel < 1e-7);
        rms[k] = ev.rms_deviation, mx[k] = ev.max_deviation, vx[k] = ev.max_vertex_deviation;
        cs_kit_ortho_destroy(&o);
    }
    assert_true(rms[1] < rms[0] && rms[2] < rms[1] && mx[2] < mx[0]);
    CS_CHECK_REL("rms joint distance, 8 x 8 over 4 x 4", rms[2] / rms[0], 0.4);
    CS_CHECK_REL("largest joint distance, 8 x 8 (of l0)", mx[2], 5e-4);
    /* The corners off S by construction (in the joints' tangent planes): second order in the spacing. */
    CS_CHECK_REL("largest vertex distance, 8 x 8 over 4 x 4", vx[2] / vx[0], 0.3);
    cs_surface_destroy(&s);
}

/* The rest map with the corner turning about d1 (κ̄_2 = 2 tan(θ/2)): its VJP against central
 * differences. */
static void kit_ortho_rest_vjp_matches_finite_differences(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_SADDLE, 0.2);
    cs_kit_ortho_def d = grid_def(4, 5);
    cs_kit_ortho *o = make_grid(s, &d);
    CS_CHECK_REL("rest map VJP (corner about d1) vs central differences",
                 cs_test_kit_rest_vjp_error(cs_kit_ortho_rational(o), 5), 1e-9);
    cs_kit_ortho_destroy(&o);
    cs_surface_destroy(&s);
}

static double preserve_at(cs_kit_ortho *o, const double *q)
{
    cs_kit_ortho_preserve_eval ev;
    cs_error err;
    cs_status st = cs_kit_ortho_preserve(o, q, &ev, NULL, &err);
    if (st != CS_OK) fail_msg("preserve: %s", err.message);
    return ev.F;
}

/* F (thesis eq. 5.10 without deployment) of a 5 x 5 grid on the saddle at a perturbed q̃ (lengths
 * × (1 ± 2 %), angles ± 0.02 rad): its adjoint gradient against central differences along a random
 * direction, every evaluation from the same warm start. */
static void kit_ortho_preserve_gradient_matches_finite_differences(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_SADDLE, 0.2);
    cs_kit_ortho_def d = grid_def(5, 5);
    cs_kit_ortho *o = make_grid(s, &d);
    cs_kit_rational *r = cs_kit_ortho_rational(o);
    cs_error err;
    cs_kit_ortho_preserve_def pd = cs_kit_ortho_preserve_def_default();
    assert_int_equal(cs_kit_ortho_preserve_start(o, &pd, &err), CS_OK);
    int64_t nv = cs_kit_rational_nvars(r), ne = cs_kit_rational_nelements(r);
    const cs_kit_element *el = cs_kit_rational_elements(r);
    double *q = cs_malloc(sizeof(double) * 4 * (size_t)nv), *g = q + nv, *dq = g + nv, *qs = dq + nv;
    memcpy(q, cs_kit_rational_q0(r), sizeof(double) * (size_t)nv);
    cs_test_rng rng = {9};
    for (int64_t i = 0; i < ne; ++i)
        for (int k = 0; k < cs_kit_kind_size(el[i].kind); ++k) {
            int64_t v = el[i].var + k;
            bool ang = el[i].kind == CS_KIT_ANGULAR;
            q[v] = ang ? q[v] + cs_test_uniform(&rng, -0.02, 0.02) : q[v] * (1 + cs_test_uniform(&rng, -0.02, 0.02));
            dq[v] = cs_test_uniform(&rng, -1, 1) * (ang ? 1 : 0.1);
        }
    cs_kit_ortho_preserve_eval ev;
    assert_int_equal(cs_kit_ortho_preserve(o, q, &ev, g, &err), CS_OK);
    printf("    perturbed q~: F %.6g (energy %.6g, fit %.6g; rms distance %.3e of l0), %d Newton its\n", ev.F,
           ev.energy_term, ev.target_term, ev.deviation, ev.newton_iterations);
    assert_true(ev.energy_term > 1.02);
    double h = 1e-5, an = 0;
    for (int64_t i = 0; i < nv; ++i) an += g[i] * dq[i];
    for (int64_t i = 0; i < nv; ++i) qs[i] = q[i] + h * dq[i];
    double fp = preserve_at(o, qs);
    for (int64_t i = 0; i < nv; ++i) qs[i] = q[i] - h * dq[i];
    double fm = preserve_at(o, qs), fd = (fp - fm) / (2 * h);
    printf("    dF/dq~ . d: adjoint %.9g, central differences %.9g\n", an, fd);
    CS_CHECK_REL("dF/dq~ vs central differences", fabs(an - fd) / fabs(fd), 2e-8);
    cs_free(q);
    cs_kit_ortho_destroy(&o);
    cs_surface_destroy(&s);
}

/* The grid's elements projected onto a few parts (cshell/kit.h: linear, end and angular kinds as
 * for C-shells), each element replaced by its part: F before and after. */
static void kit_ortho_projection_onto_parts(void **state)
{
    (void)state;
    cs_surface *s = shape(CS_SURFACE_DOME, 0.25);
    cs_kit_ortho_def d = grid_def(6, 6);
    cs_kit_ortho *o = make_grid(s, &d);
    cs_kit_rational *r = cs_kit_ortho_rational(o);
    cs_error err;
    cs_kit_ortho_preserve_def pd = cs_kit_ortho_preserve_def_default();
    assert_int_equal(cs_kit_ortho_preserve_start(o, &pd, &err), CS_OK);
    int64_t nv = cs_kit_rational_nvars(r);
    const double *q0 = cs_kit_rational_q0(r);
    cs_kit_ortho_preserve_eval e0, e1;
    assert_int_equal(cs_kit_ortho_preserve(o, q0, &e0, NULL, &err), CS_OK);
    cs_kit_projection_def prd = cs_kit_projection_def_default();
    prd.nparts[CS_KIT_LINEAR] = 4, prd.nparts[CS_KIT_END] = 2, prd.nparts[CS_KIT_ANGULAR] = 3;
    cs_kit_projection *pr = cs_kit_projection_create(nv, cs_kit_rational_nelements(r), cs_kit_rational_elements(r),
                                                     &prd, &err);
    if (!pr) fail_msg("projection: %s", err.message);
    double P;
    assert_true(cs_kit_projection_solve(pr, q0, &P, &err) >= CS_OK);
    double *q = cs_malloc(sizeof(double) * (size_t)nv);
    cs_kit_projection_apply(pr, q0, q);
    assert_int_equal(cs_kit_ortho_preserve(o, q, &e1, NULL, &err), CS_OK);
    printf("    %lld elements, P %.4g; F %.6g -> %.6g with 4 linear, 2 end, 3 angular parts (rms distance %.3e -> "
           "%.3e of l0)\n",
           (long long)cs_kit_rational_nelements(r), P, e0.F, e1.F, e0.deviation, e1.deviation);
    assert_true(e0.F > 0.99 && e0.F < 1.05 && e1.F > e0.F);
    cs_free(q);
    cs_kit_projection_destroy(&pr);
    cs_kit_ortho_destroy(&o);
    cs_surface_destroy(&s);
}

/* A 4 x 4 grid on the saddle, its preservation energy started, its elements projected onto a few
 * parts, and the stages over it (cs_kit_ortho_design). */
typedef struct grid_stages {
    cs_surface *s;
    cs_kit_ortho *o;
    cs_kit_projection *pr;
    cs_kit_opt *opt;
    int64_t nv;
    double *q;
    cs_kit_opt_row rows[64];
    int nrows;
} grid_stages;

static bool keep_row(void *ctx, const cs_kit_opt_row *row)
{
    grid_stages *g = ctx;
    if (g->nrows < 64) g->rows[g->nrows++] = *row;
    return true;
}

static void grid_stages_make(grid_stages *g)
{
    memset(g, 0, sizeof *g);
    g->s = shape(CS_SURFACE_SADDLE, 0.2);
    cs_kit_ortho_def d = grid_def(4, 4);
    g->o = make_grid(g->s, &d);
    cs_kit_rational *r = cs_kit_ortho_rational(g->o);
    cs_error err;
    cs_kit_ortho_preserve_def pd = cs_kit_ortho_preserve_def_default();
    assert_int_equal(cs_kit_ortho_preserve_start(g->o, &pd, &err), CS_OK);
    cs_kit_ortho_preserve_follow(g->o, true);
    g->nv = cs_kit_rational_nvars(r);
    g->q = cs_malloc(sizeof(double) * (size_t)g->nv);
    memcpy(g->q, cs_kit_rational_q0(r), sizeof(double) * (size_t)g->nv);
    cs_kit_projection_def prd = cs_kit_projection_def_default();
    prd.nparts[CS_KIT_LINEAR] = 3, prd.nparts[CS_KIT_END] = 2, prd.nparts[CS_KIT_ANGULAR] = 2;
    prd.weight = 10;
    g->pr = cs_kit_projection_create(g->nv, cs_kit_rational_nelements(r), cs_kit_rational_elements(r), &prd, &err);
    if (!g->pr) fail_msg("projection: %s", err.message);
    double P;
    assert_true(cs_kit_projection_solve(g->pr, g->q, &P, &err) >= CS_OK);
    cs_kit_opt_def od = cs_kit_opt_def_default();
    od.on_iteration = keep_row, od.ctx = g;
    cs_kit_design des = cs_kit_ortho_design(g->o);
    assert_string_equal(des.family->name, "orthogonal grid");
    g->opt = cs_kit_opt_create_designs(1, &des, g->pr, g->q, &od, &err);
    if (!g->opt) fail_msg("stages: %s", err.message);
}

static void grid_stages_free(grid_stages *g)
{
    cs_kit_opt_destroy(&g->opt);
    cs_kit_projection_destroy(&g->pr);
    cs_free(g->q);
    cs_kit_ortho_destroy(&g->o);
    cs_surface_destroy(&g->s);
}

static double stage1_J(cs_kit_opt *o, const double *q)
{
    double J;
    cs_error err;
    if (cs_kit_opt_stage1_eval(o, q, &J, NULL, NULL, NULL, &err) != CS_OK) fail_msg("stage 1: %s", err.message);
    return J;
}

/* Stage 1's J = F + w_c P̃ (thesis eq. 5.12) of a grid at a perturbed q̃ (lengths × (1 ± 1 %), angles
 * ± 0.01 rad): its gradient (the adjoint of F plus ∂P̃/∂q̃ at the fixed assignment) against central
 * differences along a random direction, every evaluation from the same warm start. */
static void kit_ortho_stage1_gradient_matches_finite_differences(void **state)
{
    (void)state;
    grid_stages g;
    grid_stages_make(&g);
    cs_kit_opt_follow(g.opt, false);
    cs_kit_rational *r = cs_kit_ortho_rational(g.o);
    const cs_kit_element *el = cs_kit_rational_elements(r);
    int64_t nv = g.nv;
    double *q = cs_malloc(sizeof(double) * 3 * (size_t)nv), *gr = q + nv, *dq = gr + nv;
    memcpy(q, g.q, sizeof(double) * (size_t)nv);
    double lrho = cs_kit_projection_length_scale(g.pr);
    cs_test_rng rng = {11};
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        for (int k = 0; k < cs_kit_kind_size(el[i].kind); ++k) {
            int64_t v = el[i].var + k;
            bool ang = el[i].kind == CS_KIT_ANGULAR;
            q[v] = ang ? q[v] + cs_test_uniform(&rng, -0.01, 0.01) : q[v] * (1 + cs_test_uniform(&rng, -0.01, 0.01));
            dq[v] = cs_test_uniform(&rng, -1, 1) * (ang ? 1 : lrho);
        }
    double J, F, P, an = 0, h = 1e-6;
    cs_error err;
    assert_int_equal(cs_kit_opt_stage1_eval(g.opt, q, &J, &F, &P, gr, &err), CS_OK);
    printf("    stage 1 at a perturbed q~: J %.9g = F %.9g + P %.6g\n", J, F, P);
    assert_true(P > 1e-3 * J && F > 1.001);
    for (int64_t i = 0; i < nv; ++i) an += gr[i] * dq[i];
    double *qs = cs_malloc(sizeof(double) * (size_t)nv);
    for (int64_t i = 0; i < nv; ++i) qs[i] = q[i] + h * dq[i];
    double fp = stage1_J(g.opt, qs);
    for (int64_t i = 0; i < nv; ++i) qs[i] = q[i] - h * dq[i];
    double fm = stage1_J(g.opt, qs), fd = (fp - fm) / (2 * h);
    printf("    dJ/dq~ . d: gradient %.9g, central differences %.9g\n", an, fd);
    CS_CHECK_REL("stage 1 dJ/dq~ (orthogonal grid) vs central differences", fabs(an - fd) / fabs(fd), 2e-9);
    cs_free(qs), cs_free(q);
    grid_stages_free(&g);
}

/* Stage 1 on the grid decreases J by a fifth or more in 6 iterations (its accepted iterates never
 * increase it); stage 2 (4 iterations) from the result keeps the assignment and orientations,
 * decreases F over the parts by a fifth or more, and leaves every element equal to its part
 * (mirrored as assigned). */
static void kit_ortho_stages_decrease_the_objective(void **state)
{
    (void)state;
    grid_stages g;
    grid_stages_make(&g);
    cs_error err;
    cs_opt_report rep;
    cs_status st = cs_kit_opt_stage1(g.opt, g.q, 6, &rep, &err);
    if (st < CS_OK) fail_msg("stage 1: %s", err.message);
    assert_true(g.nrows >= 2 && g.rows[0].stage == 1);
    int n1 = g.nrows;
    for (int i = 1; i < n1; ++i) assert_true(g.rows[i].J <= g.rows[i - 1].J * (1 + 1e-12));
    printf("    stage 1: %lld iterations (%s): J %.6g (F %.6g, P %.4g) -> %.6g (F %.6g, P %.4g)\n",
           (long long)rep.iterations, cs_opt_status_name(rep.status), g.rows[0].J, g.rows[0].F, g.rows[0].P,
           g.rows[n1 - 1].J, g.rows[n1 - 1].F, g.rows[n1 - 1].P);
    assert_true(g.rows[n1 - 1].J < 0.8 * g.rows[0].J);
    int64_t ne = cs_kit_rational_nelements(cs_kit_ortho_rational(g.o)), nval = cs_kit_projection_nvalues(g.pr);
    int64_t *assign = cs_malloc(sizeof(int64_t) * (size_t)ne);
    bool *mirror = cs_malloc(sizeof(bool) * (size_t)ne);
    memcpy(assign, cs_kit_projection_assignment(g.pr), sizeof(int64_t) * (size_t)ne);
    memcpy(mirror, cs_kit_projection_mirrored(g.pr), sizeof(bool) * (size_t)ne);
    double *v = cs_malloc(sizeof(double) * (size_t)nval), *qk = cs_malloc(sizeof(double) * (size_t)g.nv);
    cs_kit_projection_values(g.pr, v);
    st = cs_kit_opt_stage2(g.opt, v, 4, &rep, &err);
    if (st < CS_OK) fail_msg("stage 2: %s", err.message);
    assert_true(g.nrows > n1 && g.rows[n1].stage == 2);
    printf("    stage 2: %lld iterations (%s): F %.6g -> %.6g\n", (long long)rep.iterations,
           cs_opt_status_name(rep.status), g.rows[n1].F, g.rows[g.nrows - 1].F);
    assert_true(g.rows[g.nrows - 1].F < 0.8 * g.rows[n1].F && g.rows[g.nrows - 1].P == 0);
    assert_memory_equal(assign, cs_kit_projection_assignment(g.pr), sizeof(int64_t) * (size_t)ne);
    assert_memory_equal(mirror, cs_kit_projection_mirrored(g.pr), sizeof(bool) * (size_t)ne);
    double *w = cs_malloc(sizeof(double) * (size_t)nval);
    cs_kit_projection_values(g.pr, w);
    assert_memory_equal(v, w, sizeof(double) * (size_t)nval);
    /* every element its part: the realized q̃ is stage 2's last accepted design */
    cs_kit_projection_apply(g.pr, g.q, qk);
    const cs_kit_element *el = cs_kit_rational_elements(cs_kit_ortho_rational(g.o));
    int64_t off[CS_KIT_NKINDS] = {0, 2 * cs_kit_projection_nparts(g.pr, CS_KIT_LINEAR), 0};
    off[2] = off[1] + cs_kit_projection_nparts(g.pr, CS_KIT_END);
    for (int64_t i = 0; i < ne; ++i) {
        const double *p = v + off[el[i].kind] + cs_kit_kind_size(el[i].kind) * assign[i], *x = qk + el[i].var;
        if (el[i].kind == CS_KIT_ANGULAR) assert_true(x[0] == (mirror[i] ? -p[0] : p[0]));
        else if (el[i].kind == CS_KIT_END) assert_true(x[0] == p[0]);
        else assert_true(x[mirror[i]] == p[0] && x[1 - mirror[i]] == p[1]);
    }
    double J;
    assert_int_equal(cs_kit_opt_stage2_eval(g.opt, v, &J, NULL, &err), CS_OK);
    assert_true(J == g.rows[g.nrows - 1].F);
    cs_free(assign), cs_free(mirror), cs_free(v), cs_free(w), cs_free(qk);
    grid_stages_free(&g);
}

/* A section with its strong axis along the surface (B_vv < B_uu), too few isolines, no attraction. */
static void kit_ortho_rejects_bad_input(void **state)
{
    (void)state;
    cs_surface *s = flat_patch();
    cs_error err;
    cs_kit_ortho_def d = grid_def(3, 3);
    double b0 = d.props.B[0];
    d.props.B[0] = d.props.B[2], d.props.B[2] = b0;
    assert_null(cs_kit_ortho_create(s, &d, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "strong axis"));
    d = grid_def(1, 3);
    assert_null(cs_kit_ortho_create(s, &d, &err));
    assert_non_null(strstr(err.message, "nu, nv"));
    d = grid_def(3, 3);
    d.surface_weight = d.position_weight = 0;
    assert_null(cs_kit_ortho_create(s, &d, &err));
    assert_non_null(strstr(err.message, "surface_weight"));
    d = grid_def(3, 3);
    d.props.GJ = NAN;
    assert_null(cs_kit_ortho_create(s, &d, &err));
    assert_non_null(strstr(err.message, "props"));
    cs_surface_destroy(&s);
}

/* cshell.ortho/1: the example file read with its surface (relative path), the lamella's section
 * upright; a lying section, an unknown key, a missing surface and a bad count named in one line. */
static void kit_ortho_file_reads_the_example(void **state)
{
    (void)state;
    cs_error err;
    cs_ortho_file *f = cs_ortho_file_load("examples/kit/ortho/dome_grid.json", &err);
    if (!f) fail_msg("%s", err.message);
    assert_true(cs_ortho_file_is("examples/kit/ortho/dome_grid.json"));
    assert_false(cs_ortho_file_is("examples/surfaces/dome.json"));
    cs_kit_ortho_def d = cs_ortho_file_def(f);
    assert_int_equal(d.nu, 6), assert_int_equal(d.nv, 6), assert_int_equal(d.edges_per_segment, 10);
    assert_string_equal(cs_ortho_file_name(f), "dome grid");
    /* E t h³ / 12 about u with h = 20 mm along v */
    CS_CHECK_REL("B_vv of the 3 x 20 mm lamella", fabs(d.props.B[2] - 1e10 * 0.003 * 8e-6 / 12) / (1e10 * 0.003 * 8e-6 / 12),
                 1e-12);
    /* the section's extents: the cut pieces' width is the height along v (cli/kit_fab.c) */
    CS_CHECK_REL("lamella height", fabs(cs_ortho_file_lamella_height(f) - 0.02) / 0.02, 1e-15);
    CS_CHECK_REL("lamella thickness", fabs(cs_ortho_file_lamella_thickness(f) - 0.003) / 0.003, 1e-15);
    cs_kit_ortho *o = make_grid(cs_ortho_file_surface(f), &d);
    assert_int_equal(cs_linkage_njoints(cs_kit_rational_linkage(cs_kit_ortho_rational(o))), 36);
    cs_kit_ortho_destroy(&o);
    cs_ortho_file_destroy(&f);
    static const char head[] = "{\"format\": \"cshell.ortho/1\", \"surface\": \"../../surfaces/dome.json\", "
                               "\"materials\": {\"m\": {\"E\": 1e10, \"nu\": 0.3}}, \"material\": \"m\", \"section\": \"s\", ";
    struct {
        const char *rest, *expect;
    } bad[] = {
        {"\"nu\": 4, \"nv\": 4, \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.02, \"height\": 0.003}}}",
         "x.json: section: 's' is stiffer about v than about u"},
        {"\"nu\": 4, \"nv\": 4, \"colour\": 1, \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.003, "
         "\"height\": 0.02}}}",
         "colour"},
        {"\"nu\": 1, \"nv\": 4, \"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.003, \"height\": 0.02}}}",
         "x.json: nu:"},
    };
    char text[1024];
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        snprintf(text, sizeof text, "%s%s", head, bad[i].rest);
        assert_null(cs_ortho_file_parse(text, "examples/kit/ortho/x.json", &err));
        printf("    %s\n", err.message);
        assert_non_null(strstr(err.message, bad[i].expect));
    }
    snprintf(text, sizeof text, "%s", "{\"format\": \"cshell.ortho/1\", \"surface\": \"missing.json\", \"nu\": 3, \"nv\": 3, "
             "\"materials\": {\"m\": {\"E\": 1e10, \"nu\": 0.3}}, \"material\": \"m\", \"section\": \"s\", "
             "\"sections\": {\"s\": {\"type\": \"rectangle\", \"width\": 0.003, \"height\": 0.02}}}");
    assert_null(cs_ortho_file_parse(text, "examples/kit/ortho/x.json", &err));
    printf("    %s\n", err.message);
    assert_int_equal(err.status, CS_ERR_IO);
    assert_non_null(strstr(err.message, "examples/kit/ortho/missing.json"));
}

int test_kit_ortho_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(kit_ortho_flat_patch_is_stress_free),
        cmocka_unit_test(kit_ortho_vault_is_stress_free),
        cmocka_unit_test(kit_ortho_dome_deviation_decreases_with_refinement),
        cmocka_unit_test(kit_ortho_rest_vjp_matches_finite_differences),
        cmocka_unit_test(kit_ortho_preserve_gradient_matches_finite_differences),
        cmocka_unit_test(kit_ortho_projection_onto_parts),
        cmocka_unit_test(kit_ortho_stage1_gradient_matches_finite_differences),
        cmocka_unit_test(kit_ortho_stages_decrease_the_objective),
        cmocka_unit_test(kit_ortho_rejects_bad_input),
        cmocka_unit_test(kit_ortho_file_reads_the_example),
    };
    return cmocka_run_group_tests_name("kit_ortho", tests, NULL, NULL);
}
