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

static double v3n(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* o = Q v (Q row-major 3 x 3; NULL = the identity). */
static void rotate_by(const double *Q, const double v[3], double o[3])
{
    double r[3];
    for (int a = 0; a < 3; ++a) r[a] = Q ? Q[3 * a] * v[0] + Q[3 * a + 1] * v[1] + Q[3 * a + 2] * v[2] : v[a];
    memcpy(o, r, sizeof r);
}

/* A propped cantilever: rod A straight along x from a clamped joint 0 to joint 1 at distance L on
 * a sliding support (normal z: a roller, free along x and y, free to rotate), with a short
 * unloaded crossing rod at each joint, N edges per segment; EI about both axes; the whole rotated
 * by Q about the origin (NULL: as is). */
static cs_linkage *propped_beam_rotated(double L, double EI, double EA, int64_t N, const double *Q)
{
    const double a = 0.1, p0[6] = {0, 0, 0, L, 0, 0};
    cs_rod_edge_props props = {EA, {EI, 0, EI}, EI / 1.3, 0};
    /* rod 0: free – J0 – J1 – free; rod 1 across J0; rod 2 across J1 */
    const int64_t js[7] = {-1, 0, 1, -1, 0, -1, 1}, je[7] = {0, 1, -1, 0, -1, 1, -1}, rod[7] = {0, 0, 0, 1, 1, 2, 2};
    const double fs[7][3] = {{-a, 0, 0}, {0}, {0}, {0, -a, 0}, {0}, {L, -a, 0}, {0}};
    const double fe[7][3] = {{0}, {0}, {L + a, 0, 0}, {0}, {0, a, 0}, {0}, {L, a, 0}};
    double p[6];
    for (int k = 0; k < 2; ++k) rotate_by(Q, p0 + 3 * k, p + 3 * k);
    cs_linkage_segment_def s[7];
    for (int k = 0; k < 7; ++k) {
        s[k] = cs_linkage_segment_def_default();
        s[k].props = props, s[k].rod = rod[k], s[k].joint_start = js[k], s[k].joint_end = je[k];
        rotate_by(Q, fs[k], s[k].free_start), rotate_by(Q, fe[k], s[k].free_end);
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 2, def.joint_positions = p, def.nsegments = 7, def.segments = s, def.edges_per_segment = N;
    cs_error err;
    cs_linkage *lk = cs_linkage_create(&def, &err);
    if (!lk) fail_msg("cs_linkage_create: %s", err.message);
    return lk;
}

static cs_linkage *propped_beam(double L, double EI, double EA, int64_t N)
{
    return propped_beam_rotated(L, EI, EA, N, NULL);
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
 * 1c). An axis plane needs no chart: the solve with the plane in the loads is the one without it,
 * bit for bit. */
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
    Ld.nvertex = 1, Ld.vertex = &vl;
    cs_error err;
    assert_int_equal(cs_linkage_sliding_axis(sl.normal), 2);
    double tilted[3] = {0, 1e-9, 1}, d[3], R[9];
    assert_int_equal(cs_linkage_sliding_axis(tilted), -1);
    assert_int_equal(cs_linkage_sliding_slot(tilted, d), 2);
    assert_true(cs_linkage_sliding_slot(sl.normal, d) == 2 && d[0] == 0 && d[1] == 0 && d[2] == 1);
    double down[3] = {0, 0, -3};
    cs_linkage_sliding_frame(down, R);
    for (int k = 0; k < 9; ++k) assert_true(R[k] == (k % 4 == 0 ? 1.0 : 0.0)); /* the identity */
    bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
    assert_int_equal(cs_linkage_support_mask(lk, 2, sup, CS_HOLD_LOCKED, fixed, &err), CS_OK);
    assert_true(fixed[zi] && !fixed[zi - 1] && !fixed[zi - 2]);
    double *q[2] = {cs_malloc(sizeof(double) * (size_t)n), cs_malloc(sizeof(double) * (size_t)n)};
    double *g[2] = {cs_malloc(sizeof(double) * (size_t)n), cs_malloc(sizeof(double) * (size_t)n)};
    double z0 = cs_linkage_state(lk)[zi];
    cs_linkage_snapshot *start = cs_linkage_snapshot_create(lk, &err);
    assert_non_null(start);
    for (int t = 0; t < 2; ++t) { /* without, then with the plane in the loads */
        Ld.nsliding = t, Ld.sliding = t ? &sl : NULL;
        cs_linkage_snapshot_restore(start, lk);
        assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
        solve_masked(lk, fixed, q[t], g[t]);
    }
    double Rz = g[1][zi];
    printf("    exact: reaction %.12e N (5P/16 %.12e), joint 1 off its plane by %.1e m\n", Rz, 5 * P / 16, q[1][zi] - z0);
    assert_true(q[1][zi] == z0);
    CS_CHECK_REL("propped cantilever: roller reaction vs 5P/16", fabs(Rz - 5 * P / 16) / (5 * P / 16), 2.5e-4);
    assert_memory_equal(q[0], q[1], sizeof(double) * (size_t)n);
    assert_memory_equal(g[0], g[1], sizeof(double) * (size_t)n);
    cs_linkage_snapshot_destroy(&start);
    for (int t = 0; t < 2; ++t) cs_free(q[t]), cs_free(g[t]);
    cs_free(fixed);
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

/* Dense n x n symmetric matrix of h (row-major, both triangles). */
static double *dense_of(const cs_sparse *h)
{
    double *d = cs_calloc((size_t)(h->n * h->n), sizeof(double));
    for (int64_t c = 0; c < h->n; ++c)
        for (int64_t k = h->colptr[c]; k < h->colptr[c + 1]; ++k)
            d[h->rowind[k] * h->n + c] = d[c * h->n + h->rowind[k]] = h->values[k];
    return d;
}

/* The chart of a tilted sliding plane (cshell/linkage_loads.h design note) at the perturbed net's
 * joint 8, normal (0.2, 0.1, 1), with a force there: at the accepted state the model's energy is
 * the linkage's, its gradient Tᵀ g_q and its Hessian Tᵀ H_q T (T the identity but for the
 * frame R on the joint's position; the dense products, to round-off) on the linkage's pattern;
 * the model's derivatives against central differences in its own variables; the three
 * coordinates of a joint position carry one lumped mass, so the modes' metric is the same in the
 * chart. */
static void loads_sliding_chart(void **state)
{
    (void)state;
    cs_test_net net = cs_test_rhombic_net();
    cs_linkage *lk = cs_test_net_linkage(&net);
    cs_free(cs_test_net_perturbed(lk, 23u));
    cs_linkage_sliding sl = {8, {0.2, 0.1, 1.0}};
    cs_linkage_joint_load jl = {8, {0.3, -0.2, 0.5}, {0, 0, 0}};
    cs_linkage_loads L = cs_linkage_loads_default();
    L.njoint = 1, L.joint = &jl, L.nsliding = 1, L.sliding = &sl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_OK);
    int64_t n = cs_linkage_nvars(lk), i0 = cs_linkage_joint_var(lk, 8) + CS_LINKAGE_P;
    double *x = cs_test_state_copy(lk), R[9], em;
    cs_linkage_sliding_frame(sl.normal, R);
    cs_model m = cs_linkage_model(lk);
    assert_int_equal(m.energy(m.ctx, x, &em, &err), CS_OK);
    assert_true(em == cs_linkage_energy(lk, x, NULL)); /* x = q at the accepted state */
    double *gq = cs_malloc(sizeof(double) * (size_t)n), *gx = cs_malloc(sizeof(double) * (size_t)n);
    double *ge = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_gradient(lk, x, gq, &err), CS_OK);
    assert_int_equal(m.gradient(m.ctx, x, gx, &err), CS_OK);
    memcpy(ge, gq, sizeof(double) * (size_t)n);
    for (int a = 0; a < 3; ++a) ge[i0 + a] = R[a] * gq[i0] + R[3 + a] * gq[i0 + 1] + R[6 + a] * gq[i0 + 2];
    CS_CHECK_REL("chart gradient vs T^T g_q", cs_test_rel_err(gx, ge, (size_t)n, 1e-300), 1e-15);
    assert_true(fabs(gx[i0] - gq[i0]) > 1e-3 * fabs(gq[i0])); /* the chart is not the identity */
    cs_sparse *hq = cs_linkage_hessian_pattern(lk, &err), *hx = cs_linkage_hessian_pattern(lk, &err);
    assert_true(hq && hx);
    assert_int_equal(cs_linkage_hessian(lk, x, hq, &err), CS_OK);
    cs_sparse_zero(hx);
    assert_int_equal(m.hessian(m.ctx, x, hx, &err), CS_OK);
    double *Hq = dense_of(hq), *Hx = dense_of(hx);
    for (int64_t c = 0; c < n; ++c) { /* Hq ← Tᵀ Hq T: the block's rows, then its columns */
        double v[3];
        for (int a = 0; a < 3; ++a) v[a] = R[a] * Hq[i0 * n + c] + R[3 + a] * Hq[(i0 + 1) * n + c] + R[6 + a] * Hq[(i0 + 2) * n + c];
        for (int a = 0; a < 3; ++a) Hq[(i0 + a) * n + c] = v[a];
    }
    for (int64_t r = 0; r < n; ++r) {
        double v[3], *row = Hq + r * n;
        for (int a = 0; a < 3; ++a) v[a] = row[i0] * R[a] + row[i0 + 1] * R[3 + a] + row[i0 + 2] * R[6 + a];
        for (int a = 0; a < 3; ++a) row[i0 + a] = v[a];
    }
    CS_CHECK_REL("chart Hessian vs T^T H_q T (dense)", cs_test_rel_err(Hx, Hq, (size_t)(n * n), 1e-300), 1e-15);
    cs_test_fd_def d = cs_test_fd_def_default();
    d.tol_energy2 = 1e-5;
    cs_test_fd_expect_linkage(lk, x, &d, 7, "tilted plane's chart");
    double *mass = cs_malloc(sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_lumped_mass(lk, true, mass, &err), CS_OK);
    assert_true(mass[i0] > 0 && mass[i0] == mass[i0 + 1] && mass[i0] == mass[i0 + 2]);
    /* a second plane at that joint has no chart of its own */
    cs_linkage_sliding two[2] = {sl, {8, {0, 0, 1}}};
    L.nsliding = 2, L.sliding = two;
    assert_int_equal(cs_linkage_set_loads(lk, &L, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "sliding support 1: joint 8 already slides on a plane"));
    cs_free(mass), cs_free(Hq), cs_free(Hx), cs_free(gq), cs_free(gx), cs_free(ge), cs_free(x);
    cs_sparse_destroy(&hq), cs_sparse_destroy(&hx);
    cs_linkage_destroy(&lk);
}

/* The propped cantilever of loads_sliding_exact with EA = 100 N (axially soft, so that the plane's
 * tilt matters), rotated by Q, its roller at joint 1 on the plane with normal `normal`, P along
 * `load` at midspan, solved: state into q, the model's gradient into g. */
static cs_linkage *inclined_beam(const double *Q, const double normal[3], const double load[3], double *q, double *g)
{
    int64_t N = 40;
    cs_linkage *lk = propped_beam_rotated(1.0, 2.0, 100.0, N, Q);
    cs_linkage_vertex_load vl = {1, N / 2, {load[0], load[1], load[2]}, {0, 0, 0}};
    cs_linkage_sliding sl = {1, {normal[0], normal[1], normal[2]}};
    cs_linkage_support sup[2] = {{0, CS_SUPPORT_FIXED, {0, 0, 0}}, {1, CS_SUPPORT_SLIDING, {normal[0], normal[1], normal[2]}}};
    cs_linkage_loads Ld = cs_linkage_loads_default();
    Ld.nvertex = 1, Ld.vertex = &vl, Ld.nsliding = 1, Ld.sliding = &sl;
    cs_error err;
    assert_int_equal(cs_linkage_set_loads(lk, &Ld, &err), CS_OK);
    int64_t n = cs_linkage_nvars(lk);
    bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
    assert_int_equal(cs_linkage_support_mask(lk, 2, sup, CS_HOLD_LOCKED, fixed, &err), CS_OK);
    solve_masked(lk, fixed, q, g);
    cs_free(fixed);
    return lk;
}

/* A roller on an inclined plane: the propped cantilever (L = 1 m, EI = 2 N m², EA = 100 N) with
 * joint 1 on the plane through it with normal n = (sin 30°, 0, cos 30°), P = 10 mN down at
 * midspan (reactions far above the solve's round-off floor of about 1e-7 N). The support pushes along n only, R n: its vertical part V = R cos 30° props the beam,
 * its horizontal part R sin 30° stretches it, and the joint slides down the plane as the beam
 * lengthens (u_x = R sin 30° L / EA, its drop u_x tan 30°). Compatibility of that drop with the
 * tip deflection 5 P L³ / 48 EI − V L³ / 3 EI of a cantilever under P at midspan and V at the tip
 * (Roark's Formulas for Stress and Strain, 7th ed., Table 8.1 cases 1a and 1c; for a rigid axis
 * V = 5P/16) gives R = (5P/16) / (cos 30° + 3 EI sin 30° tan 30° / (EA L²)), 2% below
 * 5P/16 / cos 30°. The joint stays on its plane to round-off; the reaction (the model's
 * gradient on the chart's slot, along n) balances the load with the clamp's. */
static void loads_sliding_inclined(void **state)
{
    (void)state;
    const double P = 1e-2, th = 30 * CS_DEG, L = 1.0, EI = 2.0, EA = 100.0;
    const double normal[3] = {sin(th), 0, cos(th)}, load[3] = {0, 0, -P}, axis[3] = {0, 0, 1};
    double exact = 5 * P / 16 / (cos(th) + 3 * EI * sin(th) * tan(th) / (EA * L * L));
    cs_linkage *ref = propped_beam(L, EI, EA, 40);
    int64_t n = cs_linkage_nvars(ref), p1 = cs_linkage_joint_var(ref, 1) + CS_LINKAGE_P;
    int64_t p0 = cs_linkage_joint_var(ref, 0) + CS_LINKAGE_P;
    double p1hat[3];
    memcpy(p1hat, cs_linkage_state(ref) + p1, sizeof p1hat);
    cs_linkage_destroy(&ref);
    double *q = cs_malloc(sizeof(double) * (size_t)n), *g = cs_malloc(sizeof(double) * (size_t)n);
    cs_linkage *lk = inclined_beam(NULL, axis, load, q, g);
    double V0 = g[p1 + 2]; /* the axis roller: the discrete 5P/16 with this EA */
    cs_linkage_destroy(&lk);
    lk = inclined_beam(NULL, normal, load, q, g);
    double d[3], u[3], off = 0, slide = 0;
    int a = cs_linkage_sliding_slot(normal, d);
    double R = g[p1 + a];
    for (int c = 0; c < 3; ++c) u[c] = q[p1 + c] - p1hat[c], off += d[c] * u[c], slide += u[c] * u[c];
    slide = sqrt(slide);
    printf("    30 deg plane: reaction %.12e N along n (closed form %.12e, 5P/16/cos 30 %.12e); vertical %.12e N "
           "(axis roller %.12e); joint 1 slid %.6e m, off its plane by %.1e m\n",
           R, exact, 5 * P / 16 / cos(th), R * cos(th), V0, slide, off);
    assert_int_equal(a, 2);
    /* 2.0e-4 of it is the discretization's, as for the axis roller; the tension R sin 30° stiffens the
     * beam's bending by about N L² / 10 EI ≈ 1e-4 (a beam-column effect the linear closed form leaves
     * out), which is what the ratio to the axis roller (the same discretization) leaves */
    CS_CHECK_REL("inclined roller: reaction vs closed form", fabs(R - exact) / exact, 3e-4);
    CS_CHECK_REL("inclined roller: vertical part / axis roller's vs closed form",
                 fabs(R * cos(th) / V0 - cos(th) / (cos(th) + 3 * EI * sin(th) * tan(th) / (EA * L * L))), 6e-5);
    CS_CHECK_REL("inclined roller: on its plane (|n . (p - p0)| / L)", fabs(off) / L, 1e-12);
    assert_true(slide > 1e-7 && u[0] > 0 && u[2] < 0); /* it did slide: down the plane, away from the clamp */
    double sum[3]; /* the clamp's and the roller's reactions balance the load, to the free forces' floor */
    for (int c = 0; c < 3; ++c) sum[c] = g[p0 + c] + R * d[c] + load[c];
    CS_CHECK_REL("inclined roller: reactions balance the load", v3n(sum) / P, 2e-6);
    cs_free(q), cs_free(g);
    cs_linkage_destroy(&lk);
}

/* Rotating the whole problem rotates its answer, to the solves' round-off floor (|g| ≈ 5e-7 N,
 * from the joints' stiff terms; the axis problem bent out of plane and rotated about z, with no
 * chart in either, agrees to the same 1e-7 in its vertices and eigenvalues): the propped cantilever bent in its plane (P along
 * −y at midspan, the roller's normal y: no chart) and the same structure and load rotated rigidly
 * by 30° about z (its roller on a tilted plane, normal Q e_y, through its chart; about z, as the
 * linkage's flat layout lies in the xy plane) have the same equilibrium rotated: every rod
 * vertex, the roller's and the clamp's reactions (force and moment), and the modes of the loaded
 * states (unit-mass metric: the eigenvalues and the lowest mode's motion of joint 1). */
static void loads_sliding_rotated(void **state)
{
    (void)state;
    const double th = 30 * CS_DEG, P = 0.05; /* the reactions well above the solves' round-off floor */
    const double Q[9] = {cos(th), -sin(th), 0, sin(th), cos(th), 0, 0, 0, 1}, ez[3] = {0, 1, 0}, load[3] = {0, -P, 0};
    double nq[3], lq[3];
    rotate_by(Q, ez, nq), rotate_by(Q, load, lq);
    cs_linkage *lk[2];
    double *q[2], *g[2], val[2][3], *vec[2], p1hat[2][3];
    int64_t n = 0;
    for (int t = 0; t < 2; ++t) {
        cs_linkage *probe = propped_beam(1.0, 2.0, 100.0, 40);
        n = cs_linkage_nvars(probe);
        cs_linkage_destroy(&probe);
        q[t] = cs_malloc(sizeof(double) * (size_t)n), g[t] = cs_malloc(sizeof(double) * (size_t)n);
        vec[t] = cs_malloc(sizeof(double) * (size_t)n * 3);
        cs_linkage *start = propped_beam_rotated(1.0, 2.0, 100.0, 40, t ? Q : NULL);
        memcpy(p1hat[t], cs_linkage_state(start) + cs_linkage_joint_var(start, 1) + CS_LINKAGE_P, sizeof p1hat[t]);
        cs_linkage_destroy(&start);
        lk[t] = inclined_beam(t ? Q : NULL, t ? nq : ez, t ? lq : load, q[t], g[t]);
        cs_linkage_support sup[2] = {{0, CS_SUPPORT_FIXED, {0, 0, 0}}, {1, CS_SUPPORT_SLIDING, {0, 0, 0}}};
        memcpy(sup[1].normal, t ? nq : ez, sizeof nq);
        bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
        cs_error err;
        assert_int_equal(cs_linkage_support_mask(lk[t], 2, sup, CS_HOLD_LOCKED, fixed, &err), CS_OK);
        cs_linkage_modes_def md = cs_linkage_modes_def_default();
        md.fixed = fixed;
        cs_eigen_report er;
        assert_int_equal(cs_linkage_lowest_modes(lk[t], &md, 3, val[t], vec[t], &er, &err), CS_OK);
        cs_free(fixed);
    }
    double dmax = 0, xmax = 0; /* xmax: the largest displacement of joint 1 */
    for (int64_t s = 0; s < cs_linkage_nsegments(lk[0]); ++s) {
        const double *x0 = cs_linkage_segment_state(lk[0], s), *x1 = cs_linkage_segment_state(lk[1], s);
        for (int64_t v = 0; v < cs_rod_nvertices(cs_linkage_segment_rod(lk[0], s)); ++v) {
            double r[3];
            rotate_by(Q, x0 + 3 * v, r);
            for (int c = 0; c < 3; ++c) dmax = fmax(dmax, fabs(r[c] - x1[3 * v + c]));
        }
    }
    int64_t p1 = cs_linkage_joint_var(lk[0], 1) + CS_LINKAGE_P, j0 = cs_linkage_joint_var(lk[0], 0);
    double u[2][3], r1[2][3], f0[2][3], m0[2][3], d[3], big = 0;
    for (int t = 0; t < 2; ++t) {
        int a = cs_linkage_sliding_slot(t ? nq : ez, d);
        for (int c = 0; c < 3; ++c) {
            r1[t][c] = g[t][p1 + a] * d[c], f0[t][c] = g[t][j0 + CS_LINKAGE_P + c];
            m0[t][c] = g[t][j0 + CS_LINKAGE_OMEGA + c], u[t][c] = q[t][p1 + c] - p1hat[t][c];
        }
    }
    for (int c = 0; c < 3; ++c) xmax = fmax(xmax, fabs(u[0][c]));
    rotate_by(Q, u[0], u[0]), rotate_by(Q, r1[0], r1[0]), rotate_by(Q, f0[0], f0[0]), rotate_by(Q, m0[0], m0[0]);
    double eu = cs_test_rel_err(u[1], u[0], 3, 1e-300), er1 = cs_test_rel_err(r1[1], r1[0], 3, 1e-300);
    double ef = cs_test_rel_err(f0[1], f0[0], 3, 1e-300), em = cs_test_rel_err(m0[1], m0[0], 3, 1e-300);
    double ev = cs_test_rel_err(val[1], val[0], 3, 1e-300), v0[3], v1[3], dot = 0, nv = 0;
    for (int c = 0; c < 3; ++c) v0[c] = vec[0][p1 + c], v1[c] = vec[1][p1 + c];
    rotate_by(Q, v0, v0);
    for (int c = 0; c < 3; ++c) dot += v0[c] * v1[c], nv += v0[c] * v0[c], big = fmax(big, fabs(v1[c]));
    double sgn = dot < 0 ? -1 : 1, evec = 0;
    for (int c = 0; c < 3; ++c) evec = fmax(evec, fabs(sgn * v0[c] - v1[c]) / big);
    printf("    roller reaction %.12e N (rotated axis case %.12e); eigenvalues %.9e %.9e %.9e (axis case %.9e %.9e %.9e)\n",
           r1[1][2], r1[0][2], val[1][0], val[1][1], val[1][2], val[0][0], val[0][1], val[0][2]);
    CS_CHECK_REL("rotated problem: rod vertices (max |Q x - x'| / joint 1's motion)", dmax / xmax, 3e-7);
    CS_CHECK_REL("rotated problem: joint 1 displacement", eu, 3e-8);
    CS_CHECK_REL("rotated problem: roller reaction", er1, 1e-5);
    CS_CHECK_REL("rotated problem: clamp force", ef, 3e-8);
    CS_CHECK_REL("rotated problem: clamp moment", em, 1e-10);
    CS_CHECK_REL("rotated problem: 3 lowest eigenvalues", ev, 5e-7);
    CS_CHECK_REL("rotated problem: lowest mode at joint 1", evec, 1e-7);
    assert_true(nv > 0 && fabs(v1[0] * nq[0] + v1[1] * nq[1] + v1[2] * nq[2]) <= 1e-14 * big); /* along the plane */
    for (int t = 0; t < 2; ++t) cs_free(q[t]), cs_free(g[t]), cs_free(vec[t]), cs_linkage_destroy(&lk[t]);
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
        cmocka_unit_test(loads_sliding_chart),
        cmocka_unit_test(loads_sliding_inclined),
        cmocka_unit_test(loads_sliding_rotated),
        cmocka_unit_test(loads_vertex_couple_cantilever),
    };
    return cmocka_run_group_tests_name("loads", tests, NULL, NULL);
}
