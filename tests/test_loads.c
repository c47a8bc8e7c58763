/* Loads and sliding supports on a linkage (cshell/linkage_loads.h): derivatives against central
 * differences, balance of the reactions, and validation of a cantilever against Euler–Bernoulli
 * closed forms (tip deflection, Euler load, natural frequencies). */
#include <stdlib.h>
#include <string.h>

#include "cshell/linkage_loads.h"
#include "cshell/loads_format.h"
#include "cshell/material_library.h"
#include "cshell/linkage_modes.h"
#include "cshell/newton.h"
#include "fd_check.h"
#include "../fuzz/fuzz.h"
#include "linkage_net.h"
#include "test_util.h"

/* Every kind of load at once, large against the elastic forces so that their terms dominate. */
static void set_all_loads(cs_linkage *lk, double hold_torque)
{
    cs_linkage_joint_load jl[2] = {{4, {0.3, -0.2, 0.5}, {0.1, 0.2, -0.3}}, {7, {0, 0, -0.4}, {0.05, 0, 0}}};
    /* couples at the middle vertices of segments 5 and 8, the only ones whose edges are free (6 edges
     * per segment, both ends at joints) */
    cs_linkage_vertex_load vl[4] = {{0, 0, {0.2, 0.1, -0.3}, {0, 0, 0}}, {3, 2, {0, -0.5, 0.2}, {0, 0, 0}},
                                    {5, 3, {0.1, 0, 0}, {0.04, -0.06, 0.08}}, {8, 3, {0, 0, 0}, {-0.05, 0.02, 0.03}}};
    cs_linkage_rod_load rl[1] = {{1, {0.1, 0.3, -0.6}}};
    cs_linkage_sliding sl[1] = {{8, {0.2, 0.1, 1.0}}};
    cs_linkage_loads L = cs_linkage_loads_default();
    L.gravity[2] = -9.81;
    L.njoint = 2, L.joint = jl, L.nvertex = 4, L.vertex = vl, L.nrod = 1, L.rod = rl;
    L.nsliding = 1, L.sliding = sl, L.hold_torque = hold_torque;
    cs_error err;
    if (cs_linkage_set_loads(lk, &L, &err) != CS_OK) fail_msg("cs_linkage_set_loads: %s", err.message);
}

/* Gradient and Hessian of the linkage with every load against central differences: the forces on
 * joint-edge vertices act through the joint maps, whose second derivatives enter the Hessian. */
static void loads_derivatives(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_net_perturbed(lk, 23u);
    set_all_loads(lk, 0.02);
    assert_int_equal(cs_linkage_set_load_factor(lk, 3.0, NULL), CS_OK);
    double e = cs_linkage_energy(lk, q, NULL), el = cs_linkage_load_energy(lk, q);
    printf("    energy %.6e, of which loads %.6e\n", e, el);
    assert_true(fabs(el) > 0.5 * fabs(e - el));
    cs_test_fd_def d = cs_test_fd_def_default();
    d.tol_energy2 = 1e-5;
    cs_test_fd_expect_linkage(lk, q, &d, 5, "loaded net");
    cs_free(q);
    cs_linkage_destroy(&lk);
}

/* The load terms alone: the loaded minus the unloaded gradient is −λ f (no elastic part), in every
 * direction including the joint-edge vertices' pull-back; checked against differences of the load
 * energy only, whose relative error would show a wrong lumping or pull-back. */
static void loads_gradient_alone(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_net_perturbed(lk, 31u);
    int64_t n = cs_linkage_nvars(lk);
    double *g0 = cs_malloc(sizeof(double) * (size_t)n), *g1 = cs_malloc(sizeof(double) * (size_t)n);
    double *fd = cs_malloc(sizeof(double) * (size_t)n), *qq = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lk, q, g0, NULL), CS_OK);
    set_all_loads(lk, 0.0);
    assert_int_equal(cs_linkage_gradient(lk, q, g1, NULL), CS_OK);
    double h = 1e-6;
    for (int64_t i = 0; i < n; ++i) {
        g1[i] -= g0[i];
        memcpy(qq, q, sizeof(double) * (size_t)n);
        qq[i] = q[i] + h;
        double ep = cs_linkage_load_energy(lk, qq);
        qq[i] = q[i] - h;
        fd[i] = (ep - cs_linkage_load_energy(lk, qq)) / (2 * h);
    }
    CS_CHECK_REL("load gradient vs central differences", cs_test_rel_err(g1, fd, (size_t)n, 1e-12), 1e-8);
    cs_free(g0), cs_free(g1), cs_free(fd), cs_free(qq), cs_free(q);
    cs_linkage_destroy(&lk);
}

/* The gradient of the loads alone at q (loaded minus unloaded; loads removed after). */
static void load_gradient(cs_linkage *lk, const double *q, const cs_linkage_loads *L, double *g)
{
    int64_t n = cs_linkage_nvars(lk);
    double *g0 = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lk, q, g0, NULL), CS_OK);
    assert_int_equal(cs_linkage_set_loads(lk, L, NULL), CS_OK);
    assert_int_equal(cs_linkage_gradient(lk, q, g, NULL), CS_OK);
    for (int64_t i = 0; i < n; ++i) g[i] -= g0[i];
    assert_int_equal(cs_linkage_set_loads(lk, NULL, NULL), CS_OK);
    cs_free(g0);
}

/* A distributed load w = ρA g on every rod is the self-weight of rods of ρA = 1 kg/m: the same force
 * on every vertex (both lump w l̄/2 onto each end of every edge, the joint edges that two segments
 * of a rod share counted once), so the same generalized forces; and their resultant is the weight. */
static void loads_distributed_is_self_weight(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    g.props.rhoA = 1.0;
    cs_linkage *lk = cs_test_net_linkage(&g);
    double *q = cs_test_net_perturbed(lk, 41u);
    int64_t n = cs_linkage_nvars(lk);
    double *ga = cs_malloc(sizeof(double) * (size_t)n), *gb = cs_malloc(sizeof(double) * (size_t)n);
    cs_linkage_loads A = cs_linkage_loads_default(), B = cs_linkage_loads_default();
    A.gravity[0] = 1.5, A.gravity[2] = -9.81;
    cs_linkage_rod_load all = {-1, {1.5, 0, -9.81}};
    B.nrod = 1, B.rod = &all;
    load_gradient(lk, q, &A, ga);
    load_gradient(lk, q, &B, gb);
    CS_CHECK_REL("distributed load = self-weight of 1 kg/m rods", cs_test_rel_err(gb, ga, (size_t)n, 1e-300), 1e-13);
    double ra[3], rb[3], mass = 0;
    assert_int_equal(cs_linkage_set_loads(lk, &A, NULL), CS_OK);
    cs_linkage_load_resultant(lk, ra);
    assert_int_equal(cs_linkage_set_loads(lk, &B, NULL), CS_OK);
    cs_linkage_load_resultant(lk, rb);
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        for (int64_t e = 0; e < cs_rod_nedges(rod); ++e) mass += cs_rod_edge(rod, e)->rhoA * cs_rod_rest_lengths(rod)[e];
    }
    printf("    weight %.12g N of %.12g kg\n", -ra[2], mass);
    CS_CHECK_REL("resultant = mass g", fabs(ra[2] + 9.81 * mass) / (9.81 * mass), 1e-14);
    CS_CHECK_REL("distributed resultant = mass g", cs_test_rel_err(rb, ra, 3, 1e-300), 1e-14);
    cs_free(ga), cs_free(gb), cs_free(q);
    cs_linkage_destroy(&lk);
}

/* Out-of-range indices and non-finite values are refused with a message naming the entry. */
static void loads_invalid(void **state)
{
    (void)state;
    cs_test_net g = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&g);
    cs_error err;
    cs_linkage_loads L = cs_linkage_loads_default();
    cs_linkage_joint_load jl = {9, {0, 0, 1}, {0, 0, 0}};
    L.njoint = 1, L.joint = &jl;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "joint load 0"));
    jl.joint = 0, jl.force[1] = NAN;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    cs_linkage_sliding sl = {0, {0, 0, 0}};
    L = cs_linkage_loads_default(), L.nsliding = 1, L.sliding = &sl;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    cs_linkage_vertex_load vl = {0, 99, {0, 0, 1}, {0, 0, 0}};
    L = cs_linkage_loads_default(), L.nvertex = 1, L.vertex = &vl;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    /* a couple at vertex 2: its edge 1 touches the joint edge (a force there is fine) */
    vl.vertex = 2, vl.couple[0] = 0.1;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "vertex load 0: a couple at vertex 2 of segment 0: its edge 1 is on a joint edge"));
    vl.couple[0] = NAN;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    vl.couple[0] = 0;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_OK);
    assert_int_equal(cs_linkage_set_loads(lk, NULL, &err), CS_OK);
    assert_int_equal(cs_linkage_set_load_factor(lk, 2.0, &err), CS_ERR_INVALID); /* no loads set */
    cs_linkage_destroy(&lk);
}

/* Tip load P (−z) on the cantilever arm: the tip deflection matches Euler–Bernoulli δ = P L³ / (3 E I)
 * (e.g. Gere & Timoshenko, Mechanics of Materials, Table G-1, case 4); the support reaction balances
 * the load. The discrete clamp is the joint edge centred on the joint, which is exact for a clamp
 * at the joint point; the error left is the discretization's. */
static void loads_cantilever_tip_deflection(void **state)
{
    (void)state;
    double L = 1.0, EI = 2.0, P = 1e-4; /* δ/L ≈ 1.7e-5: linear */
    cs_linkage *lk = cs_test_cross(L, EI, 1e6, 0, 40);
    cs_linkage_vertex_load vl = {1, cs_rod_nvertices(cs_linkage_segment_rod(lk, 1)) - 1, {0, 0, -P}, {0, 0, 0}};
    cs_linkage_loads Ld = cs_linkage_loads_default();
    Ld.nvertex = 1, Ld.vertex = &vl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
    bool *fixed = cs_test_clamp_joint(lk);
    cs_model m = cs_linkage_model(lk);
    cs_newton *s = cs_newton_create(&m, fixed, NULL, &err);
    assert_non_null(s);
    double *q = cs_test_state_copy(lk);
    cs_newton_report rep;
    assert_int_equal(cs_newton_solve(s, q, &rep, &err), CS_OK);
    assert_true(rep.stable);
    const cs_rod *rod = cs_linkage_segment_rod(lk, 1);
    const double *x = cs_linkage_segment_state(lk, 1);
    int64_t nv = cs_rod_nvertices(rod);
    double delta = -x[3 * (nv - 1) + 2], tip_x = x[3 * (nv - 1)];
    double exact = P * tip_x * tip_x * tip_x / (3 * EI);
    printf("    tip deflection %.9e, Euler–Bernoulli %.9e (arm %.6f m)\n", delta, exact, tip_x);
    CS_CHECK_REL("cantilever tip deflection vs P L^3 / 3EI", fabs(delta - exact) / exact, 5e-4);
    /* the clamp's reaction = the gradient on the fixed variables: balances P */
    const double *gr = cs_newton_gradient(s);
    double rz = gr[cs_linkage_joint_var(lk, 0) + CS_LINKAGE_P + 2];
    CS_CHECK_REL("clamp reaction balances the tip load", fabs(rz - P) / P, 1e-8);
    cs_newton_destroy(&s);
    cs_free(q), cs_free(fixed);
    cs_linkage_destroy(&lk);
}

/* The clamped cross (arms L = 1 m, EI = 2 N m²) with the Euler load P_cr = π² EI / (4 L²) of a
 * clamped-free column pressing on arm 1's tip, at load factor 0; *fixed: the clamp's mask. */
static cs_linkage *euler_column(bool **fixed)
{
    double L = 1.0, EI = 2.0, Pcr = CS_PI * CS_PI * EI / (4 * L * L);
    cs_linkage *lk = cs_test_cross(L, EI, 1e7, 0, 40);
    cs_linkage_vertex_load vl = {1, cs_rod_nvertices(cs_linkage_segment_rod(lk, 1)) - 1, {-Pcr, 0, 0}, {0, 0, 0}};
    cs_linkage_loads Ld = cs_linkage_loads_default();
    Ld.nvertex = 1, Ld.vertex = &vl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
    assert_int_equal(cs_linkage_set_load_factor(lk, 0.0, &err), CS_OK);
    *fixed = cs_test_clamp_joint(lk);
    return lk;
}

/* Compressive tip load on the cantilever arm: the load ramp's critical factor is the Euler load
 * P_cr = π² EI / (4 L²) of a clamped-free column (Timoshenko & Gere, Theory of Elastic Stability,
 * §2.1), here the reference load, so λ_cr ≈ 1; the bisection brackets it to 1e-5. */
static void loads_column_euler_load(void **state)
{
    (void)state;
    bool *fixed;
    cs_linkage *lk = euler_column(&fixed);
    cs_error err;
    cs_load_ramp_def d = cs_load_ramp_def_default();
    d.fixed = fixed, d.rel_tol = 1e-5;
    int64_t n = cs_linkage_nvars(lk);
    double *mode = cs_malloc(sizeof(double) * (size_t)n);
    cs_load_ramp_report rep;
    assert_int_equal(cs_linkage_load_ramp(lk, &d, mode, &rep, &err), CS_OK);
    printf("    critical load factor %.8f (stable %.8f, lowest eigenvalue there %.3e), %d steps, %d Newton iterations\n",
           rep.lambda_critical, rep.lambda_stable, rep.lowest_eigenvalue, rep.steps, rep.newton_iterations);
    assert_int_equal(rep.end, CS_RAMP_CRITICAL);
    CS_CHECK_REL("column critical load vs Euler pi^2 EI / 4L^2", fabs(rep.lambda_critical - 1.0), 5e-4);
    /* the mode bends the loaded arm: its largest motion is at the column's tip, across the axis */
    cs_linkage_segment_info info;
    cs_linkage_segment(lk, 1, &info);
    double tip = 0, other = 0;
    for (int64_t k = 0; k < info.nvars; ++k) tip = fmax(tip, fabs(mode[info.var_offset + k]));
    cs_linkage_segment(lk, 3, &info);
    for (int64_t k = 0; k < info.nvars; ++k) other = fmax(other, fabs(mode[info.var_offset + k]));
    printf("    mode: largest entry on the column %.3e, on an unloaded arm %.3e\n", tip, other);
    assert_true(tip > 100 * other);
    cs_free(mode), cs_free(fixed);
    cs_linkage_destroy(&lk);
}

/* The cancel hook of the ramp's Newton options stops the ramp: a hook that only counts its
 * questions (the solves' iterations and the eigen-solves' operator applications) lets the column's
 * ramp run to its end; one that answers true at half that count stops it there with
 * CS_NOT_CONVERGED, "cancelled", fewer steps and the linkage at its last stable factor, above 0
 * and below the critical one. */
typedef struct ramp_questions {
    int asked, stop_at;
} ramp_questions;

static bool cancel_at(void *ctx)
{
    ramp_questions *q = ctx;
    return ++q->asked == q->stop_at;
}

static void loads_ramp_cancel(void **state)
{
    (void)state;
    cs_load_ramp_report rep[2];
    ramp_questions q[2] = {{0, -1}, {0, 0}};
    for (int pass = 0; pass < 2; ++pass) {
        bool *fixed;
        cs_linkage *lk = euler_column(&fixed);
        cs_error err;
        cs_load_ramp_def d = cs_load_ramp_def_default();
        d.fixed = fixed, d.rel_tol = 1e-5;
        if (pass == 1) q[1].stop_at = q[0].asked / 2;
        d.newton.cancel = cancel_at, d.newton.cancel_ctx = &q[pass];
        cs_status st = cs_linkage_load_ramp(lk, &d, NULL, &rep[pass], &err);
        printf("    pass %d: %d questions, %d steps, stable at %.6g%s%s\n", pass, q[pass].asked, rep[pass].steps,
               rep[pass].lambda_stable, st ? ": " : "", st ? err.message : "");
        assert_int_equal(st, pass == 0 ? CS_OK : CS_NOT_CONVERGED);
        if (pass == 1) {
            assert_non_null(strstr(err.message, "cancelled"));
            assert_int_equal(q[1].asked, q[1].stop_at);
            assert_true(rep[1].steps < rep[0].steps);
            assert_true(rep[1].lambda_stable > 0 && rep[1].lambda_stable < rep[0].lambda_critical);
            assert_true(cs_linkage_load_factor(lk) == rep[1].lambda_stable);
        }
        cs_free(fixed);
        cs_linkage_destroy(&lk);
    }
}

/* Vibrations of the clamped cross: every arm is a cantilever, so the lowest angular frequency with
 * the lumped mass is Euler–Bernoulli's ω_1 = (β_1 L)² sqrt(EI / (ρA L⁴)), β_1 L = 1.87510 (Blevins,
 * Formulas for Natural Frequency and Mode Shape, Table 8-1), as for the single rod in test_eigen.c. */
static void loads_cross_modes(void **state)
{
    (void)state;
    double L = 1.0, EI = 2.0, rhoA = 0.5;
    cs_linkage *lk = cs_test_cross(L, EI, 1e7, rhoA, 40);
    bool *fixed = cs_test_clamp_joint(lk);
    cs_linkage_modes_def d = cs_linkage_modes_def_default();
    d.metric = CS_MODES_MASS, d.fixed = fixed;
    double vals[8];
    cs_error err;
    assert_int_equal(cs_linkage_lowest_modes(lk, &d, 8, vals, NULL, NULL, &err), CS_OK);
    double bl = 1.8751040687, w1 = bl * bl * sqrt(EI / (rhoA * L * L * L * L)), worst = 0;
    for (int k = 0; k < 8; ++k) {
        double w = sqrt(vals[k]);
        worst = fmax(worst, fabs(w - w1) / w1);
        printf("    mode %d: omega %.8f rad/s (Euler-Bernoulli %.8f)\n", k + 1, w, w1);
    }
    CS_CHECK_REL("cross arms' first bending frequency (8 modes)", worst, 3e-4);
    cs_free(fixed);
    cs_linkage_destroy(&lk);
}

static const char loads_text[] =
    "{\"format\": \"cshell.loads/1\", \"self_weight\": {\"g\": 10, \"direction\": [0, 0, -2]},\n"
    " \"joint_loads\": [{\"joint\": 0, \"couple\": [0, 0, 1]}],\n"
    " \"vertex_loads\": [{\"segment\": 1, \"vertex\": 2, \"force\": [0, 1, 0]}, {\"segment\": 1, \"vertex\": 6, "
    "\"couple\": [0, 2, 0]}],\n"
    " \"distributed_loads\": [{\"load\": [0, 0, -3]}, {\"rod\": 1, \"load\": [1, 0, 0]}],\n"
    " \"supports\": [{\"joint\": 0, \"type\": \"sliding\", \"normal\": [0, 0, 1]}], \"deployment\": \"torque\"}\n";

/* The reader fills the loads, supports and hold; every refused input names the file and the field. */
static void loads_file_reader(void **state)
{
    (void)state;
    cs_error err;
    cs_loads_file *f = cs_loads_file_parse(loads_text, "l.json", &err);
    if (!f) fail_msg("%s", err.message);
    const cs_linkage_loads *L = cs_loads_file_loads(f);
    assert_true(L->gravity[2] == -10 && L->gravity[0] == 0);
    assert_int_equal(L->njoint, 1), assert_int_equal(L->nvertex, 2), assert_int_equal(L->nrod, 2);
    assert_true(L->vertex[1].couple[1] == 2 && L->vertex[1].force[1] == 0 && L->vertex[0].couple[1] == 0);
    assert_int_equal(L->rod[0].rod, -1), assert_int_equal(L->nsliding, 1);
    assert_int_equal(cs_loads_file_hold(f), CS_HOLD_TORQUE);
    int64_t ns = 0;
    assert_int_equal(cs_loads_file_supports(f, &ns)[0].kind, CS_SUPPORT_SLIDING);
    assert_int_equal(ns, 1);
    /* a plain-angle linkage has no ᾱ for the torque hold; then an index out of range */
    cs_linkage *lk = cs_test_cross(1.0, 1.0, 1e3, 1.0, 6);
    assert_int_equal(cs_loads_file_check(f, lk, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "l.json: deployment"));
    cs_loads_file_destroy(&f);
    assert_null(f);
    /* an index out of range; a couple next to the joint edge (vertex 2 of the arm from the joint;
     * its free tip is fine) */
    const struct {
        const char *text, *expect;
    } unfit[] = {
        {"{\"format\": \"cshell.loads/1\", \"vertex_loads\": [{\"segment\": 1, \"vertex\": 7, \"force\": [0, 0, 1]}]}",
         "l.json: vertex_loads[0].vertex: 7 is out of range"},
        {"{\"format\": \"cshell.loads/1\", \"vertex_loads\": [{\"segment\": 1, \"vertex\": 6, \"couple\": [0, 1, 0]}, "
         "{\"segment\": 1, \"vertex\": 2, \"couple\": [0, 1, 0]}]}",
         "l.json: vertex_loads[1].couple: the edge 1 of vertex 2 of segment 1 is on a joint edge"},
    };
    for (size_t k = 0; k < sizeof unfit / sizeof unfit[0]; ++k) {
        f = cs_loads_file_parse(unfit[k].text, "l.json", &err);
        assert_non_null(f);
        assert_int_equal(cs_loads_file_check(f, lk, &err), CS_ERR_INVALID);
        printf("    %s\n", err.message);
        if (!strstr(err.message, unfit[k].expect)) fail_msg("'%s' does not contain '%s'", err.message, unfit[k].expect);
        cs_loads_file_destroy(&f);
    }
    static const struct {
        const char *text, *expect;
    } bad[] = {
        {"{\"format\": \"cshell.loads/2\"}", "format"},
        {"{\"format\": \"cshell.loads/1\", \"wind\": 1}", "wind"},
        {"{\"format\": \"cshell.loads/1\", \"supports\": [{\"joint\": 0, \"type\": \"sliding\"}]}", "supports[0]"},
        {"{\"format\": \"cshell.loads/1\", \"supports\": [{\"joint\": 0, \"type\": \"glued\"}]}", "supports[0].type"},
        {"{\"format\": \"cshell.loads/1\", \"supports\": [{\"joint\": 2, \"type\": \"fixed\"}, "
         "{\"joint\": 2, \"type\": \"pinned\"}]}", "supports[1].joint"},
        {"{\"format\": \"cshell.loads/1\", \"joint_loads\": [{\"joint\": -1, \"force\": [0, 0, 1]}]}", "joint_loads[0].joint"},
        {"{\"format\": \"cshell.loads/1\", \"joint_loads\": [{\"joint\": 1}]}", "joint_loads[0]"},
        {"{\"format\": \"cshell.loads/1\", \"vertex_loads\": [{\"segment\": 1, \"vertex\": 2}]}", "vertex_loads[0]: give"},
        {"{\"format\": \"cshell.loads/1\", \"self_weight\": {\"direction\": [0, 0, 0]}}", "self_weight.direction"},
        {"{\"format\": \"cshell.loads/1\", \"deployment\": \"free\"}", "deployment"},
        {"{\"format\": \"cshell.loads/1\", \"distributed_loads\": [{\"load\": [0, 1]}]}", "distributed_loads[0].load"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        f = cs_loads_file_parse(bad[k].text, "bad.json", &err);
        assert_null(f);
        printf("    %s\n", err.message);
        if (!strstr(err.message, bad[k].expect)) fail_msg("message '%s' does not name '%s'", err.message, bad[k].expect);
    }
    /* the fuzz harness on the reader's own example */
    csi_fuzz_loads((const uint8_t *)loads_text, sizeof loads_text - 1);
    cs_linkage_destroy(&lk);
}

/* Library materials by name, with overrides, in a linkage file's materials. */
static void loads_material_library(void **state)
{
    (void)state;
    assert_int_equal(cs_material_library_count(), 6);
    const cs_library_material *m = cs_material_library_find("PETG");
    assert_non_null(m);
    assert_true(m->E == 2.0e9 && m->yield_stress == 50e6);
    assert_null(cs_material_library_find("unobtainium"));
    for (int64_t i = 0; i < cs_material_library_count(); ++i) {
        const cs_library_material *x = cs_material_library_get(i);
        assert_true(x->E > 0 && x->nu > -1 && x->nu < 0.5 && x->density > 0 && x->yield_stress > 0 && x->source[0]);
    }
}

/* A propped cantilever: rod A straight along x from a clamped joint 0 to joint 1 at distance L on
 * a sliding support (normal z: a roller, free along x and y, free to rotate), with a short
 * unloaded crossing rod at each joint, N edges per segment; EI about both axes. */
static cs_linkage *propped_beam(double L, double EI, double EA, int64_t N)
{
    const double a = 0.1, p[6] = {0, 0, 0, L, 0, 0};
    cs_rod_edge_props props = {EA, {EI, 0, EI}, EI / 1.3, 0};
    /* rod 0: free – J0 – J1 – free; rod 1 across J0; rod 2 across J1 */
    const int64_t js[7] = {-1, 0, 1, -1, 0, -1, 1}, je[7] = {0, 1, -1, 0, -1, 1, -1}, rod[7] = {0, 0, 0, 1, 1, 2, 2};
    const double fs[7][3] = {{-a, 0, 0}, {0}, {0}, {0, -a, 0}, {0}, {L, -a, 0}, {0}};
    const double fe[7][3] = {{0}, {0}, {L + a, 0, 0}, {0}, {0, a, 0}, {0}, {L, a, 0}};
    cs_linkage_segment_def s[7];
    for (int k = 0; k < 7; ++k) {
        s[k] = cs_linkage_segment_def_default();
        s[k].props = props, s[k].rod = rod[k], s[k].joint_start = js[k], s[k].joint_end = je[k];
        memcpy(s[k].free_start, fs[k], sizeof fs[k]), memcpy(s[k].free_end, fe[k], sizeof fe[k]);
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 2, def.joint_positions = p, def.nsegments = 7, def.segments = s, def.edges_per_segment = N;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    return lk;
}

/* The equilibrium of lk under its loads with the fixed mask; the state into q, the gradient into g. */
static void solve_masked(cs_linkage *lk, const bool *fixed, double *q, double *g)
{
    cs_error err;
    cs_model m = cs_linkage_model(lk);
    cs_newton_def nd = cs_newton_def_default();
    nd.energy_tol = 0; /* converge on the forces, as cs_linkage_analyze: the reactions are gradients */
    cs_newton *s = cs_newton_create(&m, fixed, &nd, &err);
    assert_non_null(s);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)cs_linkage_nvars(lk));
    cs_newton_report rep;
    if (cs_newton_solve(s, q, &rep, &err) != CS_OK) fail_msg("propped beam: %s", err.message);
    assert_true(rep.stable);
    memcpy(g, cs_newton_gradient(s), sizeof(double) * (size_t)cs_linkage_nvars(lk));
    cs_newton_destroy(&s);
}

/* A sliding support whose normal is an axis is exact: the propped cantilever's roller (joint 1,
 * normal z) under P at midspan. The joint stays on its plane to the last bit; its reaction (the
 * gradient on the fixed coordinate) is the closed form R = 5P/16 of a beam clamped at one end and
 * simply supported at the other (Roark's Formulas for Stress and Strain, 7th ed., Table 8.1 case
 * 1c), and the limit of the penalty form's reactions k n · (p − p̂) as k grows (Richardson
 * extrapolation in 1/k from k and 10 k), which leave the plane by R / k. */
static void loads_sliding_exact(void **state)
{
    (void)state;
    double L = 1.0, EI = 2.0, P = 1e-3;
    int64_t N = 40;
    cs_linkage *lk = propped_beam(L, EI, 1e6, N);
    int64_t n = cs_linkage_nvars(lk), zi = cs_linkage_joint_var(lk, 1) + CS_LINKAGE_P + 2;
    cs_linkage_vertex_load vl = {1, N / 2, {0, 0, -P}, {0, 0, 0}};
    cs_linkage_sliding sl = {1, {0, 0, 2}};
    cs_linkage_support sup[2] = {{0, CS_SUPPORT_FIXED, {0, 0, 0}}, {1, CS_SUPPORT_SLIDING, {0, 0, 2}}};
    cs_linkage_loads Ld = cs_linkage_loads_default();
    Ld.nvertex = 1, Ld.vertex = &vl, Ld.nsliding = 1, Ld.sliding = &sl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
    assert_int_equal(cs_linkage_sliding_axis(sl.normal), 2);
    double tilted[3] = {0, 1e-9, 1};
    assert_int_equal(cs_linkage_sliding_axis(tilted), -1);
    bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
    assert_int_equal(cs_linkage_support_mask(lk, 2, sup, CS_HOLD_LOCKED, fixed, &err), CS_OK);
    assert_true(fixed[zi] && !fixed[zi - 1] && !fixed[zi - 2]);
    double *q = cs_malloc(sizeof(double) * (size_t)n), *g = cs_malloc(sizeof(double) * (size_t)n);
    double z0 = cs_linkage_state(lk)[zi], x0 = cs_linkage_state(lk)[zi - 2];
    cs_linkage_snapshot *start = cs_linkage_snapshot_create(lk, &err); /* the planes pass through it */
    assert_non_null(start);
    solve_masked(lk, fixed, q, g);
    double R = g[zi], pen;
    cs_linkage_sliding_reactions(lk, q, &pen);
    double dx = q[zi - 2] - x0;
    printf("    exact: reaction %.12e N (5P/16 %.12e), joint 1 off its plane by %.1e m, along x %.3e m\n", R,
           5 * P / 16, q[zi] - z0, dx);
    assert_true(q[zi] == z0 && pen == 0.0);
    CS_CHECK_REL("propped cantilever: roller reaction vs 5P/16", fabs(R - 5 * P / 16) / (5 * P / 16), 2.5e-4);
    /* the penalty form of the same support: the coordinate free, stiffness k and 10 k */
    fixed[zi] = false;
    double Rk[2], off[2], rel[2] = {0.1, 1}; /* soft enough that R / k is far above round-off */
    for (int t = 0; t < 2; ++t) {
        Ld.sliding_stiffness = rel[t];
        cs_linkage_snapshot_restore(start, lk);
        assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
        solve_masked(lk, fixed, q, g);
        cs_linkage_sliding_reactions(lk, q, &Rk[t]);
        off[t] = q[zi] - z0;
    }
    double lim = Rk[1] + (Rk[1] - Rk[0]) / 9; /* R(k) = R∞ + c / k */
    printf("    penalty: reactions %.12e, %.12e N (off the plane by %.2e, %.2e m), limit %.12e N\n", Rk[0], Rk[1],
           off[0], off[1], lim);
    assert_true(off[0] < 0 && fabs(off[0]) > 1e-14 && fabs(off[0] / off[1] - 10) < 0.1);
    CS_CHECK_REL("exact roller reaction vs the penalty's limit", fabs(R - lim) / R, 5e-10);
    assert_true(fabs(Rk[0] - R) > 10 * fabs(lim - R)); /* the penalty alone is further off */
    cs_linkage_snapshot_destroy(&start);
    cs_free(q), cs_free(g), cs_free(fixed);
    cs_linkage_destroy(&lk);
}

/* A column on sliding supports: the propped beam's joint 1 held in y and z by two axis-normal
 * sliding supports (exact), free along the axis, under an axial load at joint 1: the load ramp's
 * critical factor is the Euler load of a column clamped at one end and pinned at the other,
 * P_cr = (4.4934)² EI / L² (4.4934 the root of tan x = x; Timoshenko & Gere, Theory of Elastic
 * Stability, §2.5), here the reference load. */
static void loads_sliding_column(void **state)
{
    (void)state;
    const double beta = 4.493409457909064, L = 1.0, EI = 2.0, Pcr = beta * beta * EI / (L * L);
    cs_linkage *lk = propped_beam(L, EI, 1e7, 40);
    cs_linkage_joint_load jl = {1, {-Pcr, 0, 0}, {0, 0, 0}};
    cs_linkage_sliding sl[2] = {{1, {0, 0, 1}}, {1, {0, 1, 0}}};
    cs_linkage_support sup[3] = {{0, CS_SUPPORT_FIXED, {0, 0, 0}}, {1, CS_SUPPORT_SLIDING, {0, 0, 1}},
                                 {1, CS_SUPPORT_SLIDING, {0, 1, 0}}};
    cs_linkage_loads Ld = cs_linkage_loads_default();
    Ld.njoint = 1, Ld.joint = &jl, Ld.nsliding = 2, Ld.sliding = sl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
    assert_int_equal(cs_linkage_set_load_factor(lk, 0.0, &err), CS_OK);
    int64_t n = cs_linkage_nvars(lk), p1 = cs_linkage_joint_var(lk, 1) + CS_LINKAGE_P;
    bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
    assert_int_equal(cs_linkage_support_mask(lk, 3, sup, CS_HOLD_LOCKED, fixed, &err), CS_OK);
    assert_true(!fixed[p1] && fixed[p1 + 1] && fixed[p1 + 2]);
    cs_load_ramp_def d = cs_load_ramp_def_default();
    d.fixed = fixed, d.rel_tol = 1e-5;
    cs_load_ramp_report rep;
    assert_int_equal(cs_linkage_load_ramp(lk, &d, NULL, &rep, &err), CS_OK);
    printf("    critical load factor %.8f (stable %.8f), %d steps; joint 1 moved along the axis by %.3e m\n",
           rep.lambda_critical, rep.lambda_stable, rep.steps, cs_linkage_state(lk)[p1] - L);
    assert_int_equal(rep.end, CS_RAMP_CRITICAL);
    assert_true(cs_linkage_state(lk)[p1] < L); /* the roller let the column shorten */
    /* 1.37e-3 below with 40 edges, 3.2e-4 with 80: the discretization's second order */
    CS_CHECK_REL("column on a roller: critical load vs 20.19 EI / L^2", fabs(rep.lambda_critical - 1.0), 1.5e-3);
    cs_free(fixed);
    cs_linkage_destroy(&lk);
}

/* The clamped cross's +x arm (segment 1) with a couple M at its free tip vertex, solved: the end
 * edge's turn in the xz plane (couple along y) or its material angle's change from the joint edge
 * (couple along x) into *angle, the clamp's reaction moment about the couple's axis into *reaction,
 * and the bent (or twisted) length Σ l̄_i of the vertices between the joint edge and the end edge
 * (their Voronoi lengths, over which the moment turns the rod) into *bent. */
static void cross_end_couple(int64_t N, const double M[3], double *angle, double *reaction, double *bent)
{
    double L = 1.0, EI = 2.0;
    cs_linkage *lk = cs_test_cross(L, EI, 1e6, 0, N);
    const cs_rod *rod = cs_linkage_segment_rod(lk, 1);
    int64_t nv = cs_rod_nvertices(rod), ne = nv - 1;
    cs_linkage_vertex_load vl = {1, nv - 1, {0, 0, 0}, {M[0], M[1], M[2]}};
    cs_linkage_loads Ld = cs_linkage_loads_default();
    Ld.nvertex = 1, Ld.vertex = &vl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
    bool *fixed = cs_test_clamp_joint(lk);
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n), *g = cs_malloc(sizeof(double) * (size_t)n);
    solve_masked(lk, fixed, q, g);
    const double *x = cs_linkage_segment_state(lk, 1), *lb = cs_rod_rest_lengths(rod);
    double t[3];
    for (int c = 0; c < 3; ++c) t[c] = x[3 * (nv - 1) + c] - x[3 * (nv - 2) + c];
    int ax = M[0] != 0 ? 0 : 1;
    *angle = ax == 1 ? atan2(-t[2], t[0])
                     : x[cs_rod_theta_index(rod, ne - 1)] - x[cs_rod_theta_index(rod, 0)];
    *reaction = g[cs_linkage_joint_var(lk, 0) + CS_LINKAGE_OMEGA + ax];
    *bent = 0;
    for (int64_t v = 1; v + 1 < nv; ++v) *bent += 0.5 * (lb[v - 1] + lb[v]);
    cs_free(q), cs_free(g), cs_free(fixed);
    cs_linkage_destroy(&lk);
}

/* A couple at a free rod vertex: the cantilever arm of the clamped cross (L = 1 m, EI = 2 N m²,
 * GJ = EI / 1.3) under an end couple. Bending (M along y): a circular arc of curvature M / EI
 * (pure bending, e.g. Gere & Timoshenko, Mechanics of Materials, §5.3), so the end turns by
 * M L / EI; the discrete rod bends over the Voronoi lengths of the vertices between the clamp's
 * joint edge and the end edge, on which the couple acts as a whole, so the end edge turns by
 * M Σ l̄_i / EI (Σ l̄_i = 0.98734 m with 40 edges): the closed form to first order in h, its Richardson
 * extrapolation from 40 and 80 edges to second. Torsion (M along x): the material angle turns by
 * M Σ l̄_i / GJ (linear in θ: to round-off), M L / GJ to first order. The clamp's moment balances M. */
static void loads_vertex_couple_cantilever(void **state)
{
    (void)state;
    const double EI = 2.0, GJ = EI / 1.3, M = 1.0, T = 0.1, bend[3] = {0, M, 0}, twist[3] = {T, 0, 0};
    double psi[2], r[2], lb[2];
    for (int k = 0; k < 2; ++k) cross_end_couple(40 << k, bend, &psi[k], &r[k], &lb[k]);
    double exact = M / EI, discrete = M * lb[0] / EI, rich = 2 * psi[1] - psi[0];
    printf("    bending: end rotation %.9f rad (40 edges), %.9f (80), M L/EI %.9f, M sum(l)/EI %.9f, "
           "Richardson %.9f; clamp moment %.12g N m\n", psi[0], psi[1], exact, discrete, rich, r[0]);
    CS_CHECK_REL("end couple: rotation vs M sum(l) / EI (40 edges)", fabs(psi[0] - discrete) / discrete, 1e-4);
    CS_CHECK_REL("end couple: rotation vs M L / EI (40 edges)", fabs(psi[0] - exact) / exact, 1.3e-2);
    CS_CHECK_REL("end couple: Richardson from 40, 80 edges vs M L / EI", fabs(rich - exact) / exact, 1.5e-4);
    CS_CHECK_REL("end couple: clamp moment balances M", fabs(r[0] + M) / M, 1e-8); /* R = ∂Π/∂ω = −M */
    double th, rt, lt;
    cross_end_couple(40, twist, &th, &rt, &lt);
    printf("    torsion: end twist %.12f rad, T sum(l)/GJ %.12f, T L/GJ %.12f; clamp moment %.12g N m\n", th,
           T * lt / GJ, T / GJ, rt);
    CS_CHECK_REL("end couple: twist vs T sum(l) / GJ", fabs(th - T * lt / GJ) / (T * lt / GJ), 1e-13);
    CS_CHECK_REL("end couple: twist vs T L / GJ (40 edges)", fabs(th - T / GJ) / (T / GJ), 1.3e-2);
    CS_CHECK_REL("end couple: clamp moment balances T", fabs(rt + T) / T, 1e-8);
}

int test_loads_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(loads_derivatives),
        cmocka_unit_test(loads_gradient_alone),
        cmocka_unit_test(loads_distributed_is_self_weight),
        cmocka_unit_test(loads_invalid),
        cmocka_unit_test(loads_cantilever_tip_deflection),
        cmocka_unit_test(loads_column_euler_load),
        cmocka_unit_test(loads_ramp_cancel),
        cmocka_unit_test(loads_cross_modes),
        cmocka_unit_test(loads_file_reader),
        cmocka_unit_test(loads_material_library),
        cmocka_unit_test(loads_sliding_exact),
        cmocka_unit_test(loads_sliding_column),
        cmocka_unit_test(loads_vertex_couple_cantilever),
    };
    return cmocka_run_group_tests_name("loads", tests, NULL, NULL);
}
