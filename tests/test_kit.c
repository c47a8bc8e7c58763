/* The kit of parts (cshell/kit.h): rationalized C-shells (straight elements at rigid corners) on the
 * example designs — straight curves give the straight-rod linkage, a curved lattice rationalizes
 * stress-free and deploys close to its curved original, a 6-fold symmetric layout keeps its
 * symmetry in a pre-stressed rest equilibrium, the rest map's VJP against central differences —
 * and the projection onto parts: monotone alternating updates, exact mirrored projection, the
 * bounds guarantee of Appendix B.3 and ∂P/∂q̃ against central differences. */
#include "test_util.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/deploy.h"
#include "cshell/design.h"
#include "cshell/design_format.h"
#include "cshell/kit.h"
#include "cshell/kit_ortho.h"
#include "cshell/kit_ortho_format.h"
#include "cshell/linkage.h"
#include "cshell/linkage_format.h"
#include "kit_check.h"

#define EXD "examples/designs/"

typedef struct design_fixture {
    cs_design_file *df;
    cs_linkage_file *lf;
} design_fixture;

static void load_design(design_fixture *f, const char *path)
{
    cs_error err;
    f->df = cs_design_file_load(path, &err);
    if (!f->df) fail_msg("%s", err.message);
    f->lf = cs_design_file_linkage(f->df, &err);
    if (!f->lf) fail_msg("%s", err.message);
}

static void free_design(design_fixture *f)
{
    cs_linkage_file_destroy(&f->lf);
    cs_design_file_destroy(&f->df);
}

static cs_kit_rational *rationalize_def(const cs_linkage_def *flat, double stiffness)
{
    cs_kit_rational_def def = cs_kit_rational_def_default();
    def.corner_stiffness = stiffness;
    cs_error err;
    cs_kit_rational *r = cs_kit_rational_create(flat, &def, &err);
    if (!r) fail_msg("cs_kit_rational_create: %s", err.message);
    return r;
}

static cs_kit_rational *rationalize(const design_fixture *f, double stiffness)
{
    return rationalize_def(cs_linkage_file_def(f->lf), stiffness);
}

static double energy_of(cs_linkage *lk) { return cs_linkage_energy(lk, cs_linkage_state(lk), NULL); }

/* Straight curves (rhombic.json: uniform spacing, rods ending at joints, N = 6; its nodes written
 * to 6 digits, so straight to ~1e-10 rad): every corner falls back to the chord's midpoint with
 * angle 0, and the rationalized linkage with unstiffened corners
 * has the straight-rod linkage's rest parameters and energy. */
static void kit_rational_straight_curves_give_the_straight_linkage(void **state)
{
    (void)state;
    design_fixture f;
    load_design(&f, EXD "rhombic.json");
    cs_error err;
    cs_linkage *ref = cs_linkage_file_create(f.lf, &err);
    if (!ref) fail_msg("%s", err.message);
    cs_kit_rational *r = rationalize(&f, 1.0);
    cs_linkage *lk = cs_kit_rational_linkage(r);
    int64_t ns = cs_linkage_nsegments(lk), nangles = 0;
    const cs_kit_element *el = cs_kit_rational_elements(r);
    const double *q0 = cs_kit_rational_q0(r);
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        if (el[i].kind == CS_KIT_ANGULAR) assert_true(fabs(q0[el[i].var]) < 1e-8), nangles++;
    assert_int_equal(cs_kit_rational_fallbacks(r), nangles);
    assert_true(nangles > 0 && nangles <= ns);
    int64_t np = cs_linkage_nparams(lk);
    assert_int_equal(np, cs_linkage_nparams(ref));
    double *p = cs_malloc(sizeof(double) * (size_t)np), *pr = cs_malloc(sizeof(double) * (size_t)np);
    cs_linkage_params_get(lk, p), cs_linkage_params_get(ref, pr);
    CS_CHECK_REL("rest parameters vs straight linkage", cs_test_rel_err(p, pr, (size_t)np, 1e-300), 5e-9);
    /* The same energy at a common out-of-plane perturbed state. */
    int64_t n = cs_linkage_nvars(lk);
    assert_int_equal(n, cs_linkage_nvars(ref));
    double *q = cs_malloc(sizeof(double) * (size_t)n), *qr = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(ref), sizeof(double) * (size_t)n);
    CS_CHECK_REL("state vs straight linkage", cs_test_rel_err(cs_linkage_state(lk), q, (size_t)n, 1e-300), 2e-9);
    cs_test_rng rng = {7};
    for (int64_t j = 0; j < cs_linkage_njoints(ref); ++j) q[cs_linkage_joint_var(ref, j) + 2] += cs_test_uniform(&rng, -2e-3, 2e-3);
    memcpy(qr, q, sizeof(double) * (size_t)n);
    assert_int_equal(cs_linkage_set_state(lk, q, &err), CS_OK);
    assert_int_equal(cs_linkage_set_state(ref, qr, &err), CS_OK);
    double e = energy_of(lk), er = energy_of(ref);
    assert_true(er > 0);
    CS_CHECK_REL("perturbed energy vs straight linkage", fabs(e - er) / er, 1e-8);
    cs_free(p), cs_free(pr), cs_free(q), cs_free(qr);
    cs_kit_rational_destroy(&r);
    cs_linkage_destroy(&ref);
    free_design(&f);
}

/* Deploy lk to the file's deployment (eigen branching to the file's side). */
static void deploy_as_file(const design_fixture *f, cs_linkage *lk)
{
    cs_linkage_deployment dep = cs_linkage_file_deployment(f->lf);
    cs_deploy_def dd = cs_deploy_def_default();
    dd.target_angle = dep.angle, dd.steps = dep.steps, dd.perturbation = dep.perturbation;
    int64_t n = cs_linkage_nvars(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    cs_error err;
    cs_status st = cs_linkage_deploy(lk, q, &dd, NULL, &err);
    if (st != CS_OK) fail_msg("deploy: %s", err.message);
    cs_free(q);
}

/* Root-mean-square distance between the joints of a and b over the diagonal of a's joints' box. */
static double joint_rms(cs_linkage *a, cs_linkage *b)
{
    int64_t nj = cs_linkage_njoints(a);
    double s = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t j = 0; j < nj; ++j) {
        const double *x = cs_linkage_state(a) + cs_linkage_joint_var(a, j), *y = cs_linkage_state(b) + cs_linkage_joint_var(b, j);
        for (int c = 0; c < 3; ++c) s += (x[c] - y[c]) * (x[c] - y[c]), lo[c] = fmin(lo[c], x[c]), hi[c] = fmax(hi[c], x[c]);
    }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
    return sqrt(s / (double)nj) / diag;
}

/* The annulus (annulus.json: curved rings, straight spokes, deployed to 75 degrees into a dome):
 * corners on the tangent lines (the spokes' straight segments fall back to their midpoints), a
 * stress-free assembly, rigid corners, and a deployed shape close to the curved design's. */
static void kit_rational_annulus_deploys_close_to_the_design(void **state)
{
    (void)state;
    design_fixture f;
    load_design(&f, EXD "annulus.json");
    cs_error err;
    cs_linkage *ref = cs_linkage_file_create(f.lf, &err);
    if (!ref) fail_msg("%s", err.message);
    cs_kit_rational *r = rationalize(&f, 1e3);
    cs_linkage *lk = cs_kit_rational_linkage(r);
    printf("    %lld of %lld corners by the compromise\n", (long long)cs_kit_rational_fallbacks(r),
           (long long)cs_linkage_nsegments(lk));
    double yv = cs_linkage_stiffness_volume(lk), e0 = energy_of(lk);
    printf("    assembly energy of the rationalized layout %.3e Y V0\n", e0 / yv);
    assert_true(e0 <= 1e-18 * yv);
    cs_newton_report rep;
    assert_int_equal(cs_kit_rational_rest_solve(r, &rep, &err), CS_OK);
    assert_true(rep.energy <= 1e-18 * yv);
    deploy_as_file(&f, ref);
    deploy_as_file(&f, lk);
    double rms = joint_rms(ref, lk), bend = 0;
    const cs_kit_element *el = cs_kit_rational_elements(r);
    const double *q0 = cs_kit_rational_q0(r);
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        if (el[i].kind == CS_KIT_ANGULAR)
            bend = fmax(bend, fabs(cs_kit_rational_corner_angle(r, el[i].segment) - fabs(q0[el[i].var])));
    printf("    deployed joints: rms distance to the curved design %.3e of the diagonal; corners bent by <= %.3e rad\n",
           rms, bend);
    assert_true(rms < 2.5e-3);
    assert_true(bend < 1e-3);
    cs_kit_rational_destroy(&r);
    cs_linkage_destroy(&ref);
    free_design(&f);
}

/* ring_copies.json (6-fold), made exactly symmetric (cs_design_symmetry_project): with every angle
 * scaled by 0.995 and every length by 1.002 the assembly is pre-stressed; its rest equilibrium keeps
 * the symmetry (joint distances invariant under the turn; pinned at joint 0 against rigid motion). */
static void kit_rational_symmetric_rest_equilibrium_is_symmetric(void **state)
{
    (void)state;
    cs_error err;
    cs_design_file *df = cs_design_file_load(EXD "ring_copies.json", &err);
    if (!df) fail_msg("%s", err.message);
    cs_design *d = cs_design_file_design(df);
    const cs_design_symmetry *sy = cs_design_file_symmetry(df);
    assert_non_null(sy);
    double *z = cs_malloc(sizeof(double) * (size_t)cs_design_symmetry_nvars(sy));
    double *qs = cs_malloc(sizeof(double) * (size_t)cs_design_nvars(d));
    cs_design_symmetry_project(sy, cs_design_file_q(df), z, qs);
    cs_rod_edge_props props = cs_design_file_props(df);
    cs_design_linkage dl;
    assert_int_equal(cs_design_to_linkage_def(d, qs, &props, &dl, &err), CS_OK);
    dl.def.average_angle = true, dl.def.pin_joint = 0;
    cs_kit_rational *r = rationalize_def(&dl.def, 1e3);
    cs_design_linkage_free(&dl);
    cs_linkage *lk = cs_kit_rational_linkage(r);
    int64_t nv = cs_kit_rational_nvars(r), nj = cs_linkage_njoints(lk);
    double *qt = cs_malloc(sizeof(double) * (size_t)nv);
    const cs_kit_element *el = cs_kit_rational_elements(r);
    memcpy(qt, cs_kit_rational_q0(r), sizeof(double) * (size_t)nv);
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        for (int k = 0; k < cs_kit_kind_size(el[i].kind); ++k) qt[el[i].var + k] *= el[i].kind == CS_KIT_ANGULAR ? 0.995 : 1.002;
    /* The turn by 2π/6 about the origin maps joints onto joints. */
    int64_t *img = cs_malloc(sizeof(int64_t) * (size_t)nj);
    const double *s0 = cs_linkage_state(lk);
    for (int64_t j = 0; j < nj; ++j) {
        const double *p = s0 + cs_linkage_joint_var(lk, j);
        double c = cos(CS_PI / 3), s = sin(CS_PI / 3), x = c * p[0] - s * p[1], y = s * p[0] + c * p[1], best = INFINITY;
        for (int64_t k = 0; k < nj; ++k) {
            const double *o = s0 + cs_linkage_joint_var(lk, k);
            double dd = hypot(o[0] - x, o[1] - y);
            if (dd < best) best = dd, img[j] = k;
        }
        assert_true(best < 1e-12);
    }
    assert_int_equal(cs_kit_rational_set(r, qt, &err), CS_OK);
    cs_newton_report rep;
    cs_status st = cs_kit_rational_rest_solve(r, &rep, &err);
    double yv = cs_linkage_stiffness_volume(lk);
    printf("    rest solve: status %d, |g| %.3e N, stable %d\n", st, rep.grad_norm, rep.stable);
    assert_int_equal(st, CS_OK);
    printf("    pre-stressed rest energy %.3e Y V0 (%d Newton iterations)\n", rep.energy / yv, rep.iterations);
    assert_true(rep.energy > 1e-9 * yv);
    const double *x = cs_linkage_state(lk);
    double worst = 0, scale = 0;
    for (int64_t a = 0; a < nj; ++a)
        for (int64_t b = 0; b < nj; ++b) {
            const double *pa = x + cs_linkage_joint_var(lk, a), *pb = x + cs_linkage_joint_var(lk, b);
            const double *qa = x + cs_linkage_joint_var(lk, img[a]), *qb = x + cs_linkage_joint_var(lk, img[b]);
            double d1 = sqrt((pa[0] - pb[0]) * (pa[0] - pb[0]) + (pa[1] - pb[1]) * (pa[1] - pb[1]) + (pa[2] - pb[2]) * (pa[2] - pb[2]));
            double d2 = sqrt((qa[0] - qb[0]) * (qa[0] - qb[0]) + (qa[1] - qb[1]) * (qa[1] - qb[1]) + (qa[2] - qb[2]) * (qa[2] - qb[2]));
            worst = fmax(worst, fabs(d1 - d2)), scale = fmax(scale, d1);
        }
    CS_CHECK_REL("joint distances under the 6-fold turn", worst / scale, 1e-12);
    cs_free(qt), cs_free(img), cs_free(z), cs_free(qs);
    cs_kit_rational_destroy(&r);
    cs_design_file_destroy(&df);
}

/* (∂p/∂q̃)ᵀ w against central differences of the rest map, and refused q̃. */
static void kit_rational_rest_vjp_matches_finite_differences(void **state)
{
    (void)state;
    design_fixture f;
    load_design(&f, EXD "curved_lattice.json");
    cs_kit_rational *r = rationalize(&f, 1e3);
    CS_CHECK_REL("rest map VJP vs central differences", cs_test_kit_rest_vjp_error(r, 3), 1e-9);
    int64_t nv = cs_kit_rational_nvars(r), np = cs_linkage_nparams(cs_kit_rational_linkage(r));
    double *qp = cs_malloc(sizeof(double) * (size_t)nv), *pp = cs_malloc(sizeof(double) * (size_t)np);
    const double *q0 = cs_kit_rational_q0(r);
    cs_error err;
    /* A piece shorter than half its joint edge, an angle of pi, a NaN. */
    memcpy(qp, q0, sizeof(double) * (size_t)nv);
    qp[0] = 1e-6;
    assert_int_equal(cs_kit_rational_rest_params(r, qp, pp, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "joint edge"));
    memcpy(qp, q0, sizeof(double) * (size_t)nv);
    qp[nv - 1] = CS_PI;
    assert_int_equal(cs_kit_rational_set(r, qp, &err), CS_ERR_INVALID);
    qp[nv - 1] = NAN;
    assert_int_equal(cs_kit_rational_set(r, qp, &err), CS_ERR_INVALID);
    cs_kit_rational_def def = cs_kit_rational_def_default();
    def.corner_stiffness = 0.5;
    assert_null(cs_kit_rational_create(cs_linkage_file_def(f.lf), &def, &err));
    assert_int_equal(err.status, CS_ERR_INVALID);
    cs_free(qp), cs_free(pp);
    cs_kit_rational_destroy(&r);
    free_design(&f);
}

/* ---------------------------------------------------------------------------------- */

/* Random elements: nl linear (lengths in [lo, hi]), ne end, na angular (in [-amax, amax]). */
typedef struct elem_set {
    int64_t n, nv;
    cs_kit_element el[200];
    double q[400];
} elem_set;

static void random_elements(elem_set *s, cs_test_rng *rng, int nl, int ne, int na, double lo, double hi, double amax)
{
    s->n = 0, s->nv = 0;
    for (int i = 0; i < nl + ne + na; ++i) {
        cs_kit_kind k = i < nl ? CS_KIT_LINEAR : i < nl + ne ? CS_KIT_END : CS_KIT_ANGULAR;
        s->el[s->n++] = (cs_kit_element){k, s->nv, 0, k == CS_KIT_ANGULAR ? -1 : 0, k == CS_KIT_ANGULAR ? 0 : -1};
        for (int a = 0; a < cs_kit_kind_size(k); ++a)
            s->q[s->nv++] = k == CS_KIT_ANGULAR ? cs_test_uniform(rng, -amax, amax) : cs_test_uniform(rng, lo, hi);
    }
}

static cs_kit_projection *make_projection(const elem_set *s, int64_t ml, int64_t me, int64_t ma, uint64_t seed)
{
    cs_kit_projection_def def = cs_kit_projection_def_default();
    def.nparts[CS_KIT_LINEAR] = ml, def.nparts[CS_KIT_END] = me, def.nparts[CS_KIT_ANGULAR] = ma, def.seed = seed;
    cs_error err;
    cs_kit_projection *pr = cs_kit_projection_create(s->nv, s->n, s->el, &def, &err);
    if (!pr) fail_msg("%s", err.message);
    return pr;
}

/* Every half-step of the alternating minimization (eq. 5.7, 5.8) keeps or lowers P̃. */
static void kit_projection_updates_never_increase(void **state)
{
    (void)state;
    cs_test_rng rng = {11};
    int64_t rounds = 0;
    for (uint64_t seed = 1; seed <= 20; ++seed) {
        elem_set s;
        random_elements(&s, &rng, 60, 12, 40, 0.05, 0.4, 2.5);
        cs_kit_projection *pr = make_projection(&s, 6, 3, 5, seed);
        double P;
        cs_error err;
        assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_OK);
        int64_t n;
        const double *h = cs_kit_projection_history(pr, &n);
        assert_true(n >= 3);
        for (int64_t k = 1; k < n; ++k)
            if (!(h[k] <= h[k - 1] * (1 + 1e-14))) fail_msg("seed %llu: P rose from %.17g to %.17g at half-step %lld",
                                                         (unsigned long long)seed, h[k - 1], h[k], (long long)k);
        assert_true(h[n - 1] < h[0]);
        assert_true(fabs(h[n - 1] - P) <= 1e-15 * P);
        rounds += n;
        cs_kit_projection_destroy(&pr);
    }
    printf("    20 random sets: %lld half-steps, none increased P\n", (long long)rounds);
}

/* Mirrored inputs ((a, b) with (b, a), θ with −θ) project exactly onto as many parts as there are
 * distinct pairs, each pair on one part, used once plain and once mirrored. */
static void kit_projection_mirrored_inputs_are_exact(void **state)
{
    (void)state;
    elem_set s = {0};
    const double len[3][2] = {{0.1, 0.25}, {0.2, 0.3}, {0.15, 0.15}}, ang[2] = {0.3, 1.1};
    for (int r = 0; r < 2; ++r)
        for (int i = 0; i < 3; ++i) {
            s.el[s.n++] = (cs_kit_element){CS_KIT_LINEAR, s.nv, 0, 0, -1};
            s.q[s.nv++] = len[i][r], s.q[s.nv++] = len[i][1 - r];
        }
    for (int r = 0; r < 2; ++r)
        for (int i = 0; i < 2; ++i) {
            s.el[s.n++] = (cs_kit_element){CS_KIT_ANGULAR, s.nv, 0, -1, 0};
            s.q[s.nv++] = r ? -ang[i] : ang[i];
        }
    cs_kit_projection *pr = make_projection(&s, 3, 0, 2, 5);
    double P;
    cs_error err;
    assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_OK);
    assert_true(P == 0);
    const int64_t *c = cs_kit_projection_assignment(pr);
    const bool *m = cs_kit_projection_mirrored(pr);
    for (int i = 0; i < 3; ++i) {
        assert_int_equal(c[i], c[3 + i]);
        if (len[i][0] != len[i][1]) assert_true(m[i] != m[3 + i]);
    }
    for (int i = 0; i < 2; ++i) assert_int_equal(c[6 + i], c[8 + i]), assert_true(!m[6 + i] && m[8 + i]);
    double out[20];
    cs_kit_projection_apply(pr, s.q, out);
    for (int64_t i = 0; i < s.nv; ++i) assert_true(out[i] == s.q[i]);
    cs_kit_projection_destroy(&pr);
}

/* Appendix B.3: elements within the bounds give parts within them, for any assignment. */
static void kit_projection_parts_respect_element_bounds(void **state)
{
    (void)state;
    cs_test_rng rng = {21};
    const double lo = 0.07, hi = 0.31, amax = 1.3;
    for (int trial = 0; trial < 20; ++trial) {
        elem_set s;
        random_elements(&s, &rng, 40, 10, 30, lo, hi, amax);
        cs_kit_projection *pr = make_projection(&s, 5, 2, 4, (uint64_t)trial + 1);
        int64_t assign[200];
        for (int64_t i = 0; i < s.n; ++i) {
            int64_t m = s.el[i].kind == CS_KIT_LINEAR ? 5 : s.el[i].kind == CS_KIT_END ? 2 : 4;
            assign[i] = (int64_t)(cs_test_uniform(&rng, 0, 1) * (double)m) % m;
        }
        cs_error err;
        double P;
        if (trial % 2) assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_OK);
        else {
            assert_int_equal(cs_kit_projection_set_assignment(pr, s.q, assign, &err), CS_OK);
            assert_int_equal(cs_kit_projection_fixed(pr, s.q, &P, NULL, &err), CS_OK);
        }
        const double *pl = cs_kit_projection_parts(pr, CS_KIT_LINEAR), *pe = cs_kit_projection_parts(pr, CS_KIT_END),
                     *pa = cs_kit_projection_parts(pr, CS_KIT_ANGULAR);
        for (int i = 0; i < 5; ++i) assert_true(pl[2 * i] >= lo && pl[2 * i + 1] <= hi && pl[2 * i] <= pl[2 * i + 1]);
        for (int i = 0; i < 2; ++i) assert_true(pe[i] >= lo && pe[i] <= hi);
        for (int i = 0; i < 4; ++i) assert_true(pa[i] >= 0 && pa[i] <= amax);
        cs_kit_projection_destroy(&pr);
    }
}

/* ∂P/∂q̃ of cs_kit_projection_fixed at q (nv entries) along a random direction against central
 * differences (h = 1e-6), within tol. */
static void check_projection_gradient(cs_kit_projection *pr, const double *q, int64_t nv, cs_test_rng *rng,
                                      const char *label, double tol)
{
    double P, g[400], dq[400], qp[400], qm[400], Pp, Pm;
    cs_error err;
    assert_int_equal(cs_kit_projection_fixed(pr, q, &P, g, &err), CS_OK);
    double h = 1e-6, an = 0;
    for (int64_t i = 0; i < nv; ++i) {
        dq[i] = cs_test_uniform(rng, -1, 1);
        qp[i] = q[i] + h * dq[i], qm[i] = q[i] - h * dq[i], an += g[i] * dq[i];
    }
    assert_int_equal(cs_kit_projection_fixed(pr, qp, &Pp, NULL, &err), CS_OK);
    assert_int_equal(cs_kit_projection_fixed(pr, qm, &Pm, NULL, &err), CS_OK);
    double fd = (Pp - Pm) / (2 * h);
    CS_CHECK_REL(label, fabs(an - fd) / fabs(fd), tol);
}

/* Part values whose linear part has its longer length first (stage 2 moves both lengths freely) are
 * stored sorted, every element that used the part using it mirrored instead: the elements built
 * from the parts are the same bits, and the kit file's rule (shorter length first) holds. */
static void kit_projection_unsorted_part_values_are_sorted(void **state)
{
    (void)state;
    cs_test_rng rng = {43};
    elem_set s;
    random_elements(&s, &rng, 30, 8, 20, 0.05, 0.4, 2.5);
    cs_kit_projection *pr = make_projection(&s, 4, 2, 3, 9);
    double P, v[64], q1[400], q2[400];
    cs_error err;
    assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_OK);
    int64_t nval = cs_kit_projection_nvalues(pr), used = 0;
    assert_true(nval <= 64);
    cs_kit_projection_values(pr, v);
    double t = v[2]; /* linear part 1 (the linear parts come first) */
    v[2] = v[3], v[3] = t;
    assert_true(v[2] > v[3]);
    for (int64_t i = 0; i < s.n; ++i) used += s.el[i].kind == CS_KIT_LINEAR && cs_kit_projection_assignment(pr)[i] == 1;
    assert_true(used > 0);
    cs_kit_projection_realize(pr, v, s.q, q1);
    assert_int_equal(cs_kit_projection_set_values(pr, v, &err), CS_OK);
    cs_kit_projection_apply(pr, s.q, q2);
    assert_memory_equal(q1, q2, sizeof(double) * (size_t)s.nv);
    const double *lin = cs_kit_projection_parts(pr, CS_KIT_LINEAR);
    for (int64_t c = 0; c < 4; ++c) assert_true(lin[2 * c] <= lin[2 * c + 1]);
    assert_true(lin[2] == v[3] && lin[3] == v[2]);
    cs_kit_projection_destroy(&pr);
}

/* ∂P/∂q̃ at a fixed assignment and orientation against central differences. */
static void kit_projection_gradient_matches_finite_differences(void **state)
{
    (void)state;
    cs_test_rng rng = {31};
    elem_set s;
    random_elements(&s, &rng, 30, 8, 20, 0.05, 0.4, 2.5);
    cs_kit_projection *pr = make_projection(&s, 4, 2, 3, 9);
    double P;
    cs_error err;
    assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_OK);
    check_projection_gradient(pr, s.q, s.nv, &rng, "dP/dq~ vs central differences", 1e-8);
    /* Refused input: a non-positive length; a kind with elements but no parts. */
    s.q[0] = -0.1;
    assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "element 0"));
    cs_kit_projection_destroy(&pr);
    cs_kit_projection_def def = cs_kit_projection_def_default();
    def.nparts[CS_KIT_END] = 0;
    assert_null(cs_kit_projection_create(s.nv, s.n, s.el, &def, &err));
    assert_non_null(strstr(err.message, "end part"));
}

/* ---------------------------------------------------------------------------------- */
/* Kit optimization */

#define KIT_DATA "tests/data/kit/"

/* A design with its rationalization and its preservation energy against its curved deployed joints. */
typedef struct kit_design_fixture {
    design_fixture f;
    cs_kit_rational *r;
    cs_kit_preserve *pv;
} kit_design_fixture;

static void kit_design_load(kit_design_fixture *k, const char *path)
{
    load_design(&k->f, path);
    k->r = rationalize(&k->f, 1e3);
    cs_error err;
    cs_linkage *curved = cs_linkage_file_create(k->f.lf, &err);
    if (!curved) fail_msg("%s", err.message);
    deploy_as_file(&k->f, curved);
    int64_t nj = cs_linkage_njoints(curved);
    double *target = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    for (int64_t j = 0; j < nj; ++j)
        memcpy(target + 3 * j, cs_linkage_state(curved) + cs_linkage_joint_var(curved, j) + CS_LINKAGE_P,
               sizeof(double) * 3);
    cs_kit_preserve_def def = cs_kit_preserve_def_default();
    cs_linkage_deployment dep = cs_linkage_file_deployment(k->f.lf);
    def.deploy.target_angle = dep.angle, def.deploy.steps = dep.steps, def.deploy.perturbation = dep.perturbation;
    k->pv = cs_kit_preserve_create(k->r, target, &def, &err);
    if (!k->pv) fail_msg("cs_kit_preserve_create: %s", err.message);
    cs_free(target);
    cs_linkage_destroy(&curved);
}

static void kit_design_free(kit_design_fixture *k)
{
    cs_kit_preserve_destroy(&k->pv);
    cs_kit_rational_destroy(&k->r);
    free_design(&k->f);
}

/* Central differences of f along d at x (n entries; h the step), every value a full solve. */
typedef cs_status (*kit_fn)(void *ctx, const double *x, double *f);

static double central(kit_fn fn, void *ctx, const double *x, const double *d, int64_t n, double h)
{
    double *y = cs_malloc(sizeof(double) * (size_t)n), fp = 0, fm = 0;
    for (int64_t i = 0; i < n; ++i) y[i] = x[i] + h * d[i];
    assert_int_equal(fn(ctx, y, &fp), CS_OK);
    for (int64_t i = 0; i < n; ++i) y[i] = x[i] - h * d[i];
    assert_int_equal(fn(ctx, y, &fm), CS_OK);
    cs_free(y);
    return (fp - fm) / (2 * h);
}

static cs_status preserve_fn(void *ctx, const double *x, double *f)
{
    cs_kit_preserve_eval ev;
    cs_error err;
    cs_status st = cs_kit_preserve_evaluate(ctx, x, &ev, NULL, &err);
    *f = ev.F;
    return st;
}

/* q̃ of a rationalization moved off its start: lengths × (1 ± 2 %), angles × (1 ± 3 %), so that the
 * rest state is pre-stressed and the deployed joints leave the target. */
static void perturbed_q(cs_kit_rational *r, cs_test_rng *rng, double *q)
{
    const cs_kit_element *el = cs_kit_rational_elements(r);
    memcpy(q, cs_kit_rational_q0(r), sizeof(double) * (size_t)cs_kit_rational_nvars(r));
    for (int64_t i = 0; i < cs_kit_rational_nelements(r); ++i)
        for (int a = 0; a < cs_kit_kind_size(el[i].kind); ++a)
            q[el[i].var + a] *= 1 + cs_test_uniform(rng, -1, 1) * (el[i].kind == CS_KIT_ANGULAR ? 0.03 : 0.02);
}

/* dF/dq̃ of one design (adjoint through x_r and x_d, the corner angles through κ̄) against central
 * differences of full solves from the same warm start, along a random direction and along one
 * length and one corner angle alone. */
static void kit_preserve_gradient_matches_finite_differences(void **state)
{
    (void)state;
    kit_design_fixture k;
    kit_design_load(&k, KIT_DATA "lattice_mobius35.json");
    int64_t nv = cs_kit_rational_nvars(k.r);
    double *q = cs_malloc(sizeof(double) * (size_t)nv), *g = cs_malloc(sizeof(double) * (size_t)nv),
           *d = cs_malloc(sizeof(double) * (size_t)nv);
    cs_test_rng rng = {11};
    perturbed_q(k.r, &rng, q);
    cs_kit_preserve_follow(k.pv, false);
    cs_kit_preserve_eval ev0, ev;
    cs_error err;
    assert_int_equal(cs_kit_preserve_evaluate(k.pv, cs_kit_rational_q0(k.r), &ev0, NULL, &err), CS_OK);
    assert_int_equal(cs_kit_preserve_evaluate(k.pv, q, &ev, g, &err), CS_OK);
    printf("    start: F %.6g (energy %.6g, target %.6g, deviation %.3g %%); perturbed: F %.6g (rest %.3g J, "
           "deviation %.3g %%)\n", ev0.F, ev0.energy_term, ev0.target_term, 100 * ev0.deviation, ev.F, ev.rest_energy,
           100 * ev.deviation);
    assert_true(ev.rest_energy > 1e-6 * ev.energy && ev.deviation > ev0.deviation);
    double lrho = 0.04, an = 0;
    for (int64_t i = 0; i < nv; ++i) d[i] = cs_test_uniform(&rng, -1, 1), an += g[i] * d[i];
    const cs_kit_element *el = cs_kit_rational_elements(k.r);
    for (int64_t i = 0; i < cs_kit_rational_nelements(k.r); ++i)
        if (el[i].kind != CS_KIT_ANGULAR) d[el[i].var] *= lrho, d[el[i].var + cs_kit_kind_size(el[i].kind) - 1] *= lrho;
    an = 0;
    for (int64_t i = 0; i < nv; ++i) an += g[i] * d[i];
    /* the error falls as h² down to h = 1e-7 (1.4e-2, 1.4e-4, 1.4e-6, 3.2e-8, 3.5e-9 for h = 1e-3 .. 1e-7):
     * truncation, not the gradient */
    double fd = central(preserve_fn, k.pv, q, d, nv, 1e-7);
    CS_CHECK_REL("dF/dq~ (random direction) vs central differences", fabs(an - fd) / fabs(fd), 2e-8);
    int64_t il = el[0].var, ia = el[cs_kit_rational_nelements(k.r) - 1].var;
    int64_t idx[2] = {il, ia};
    static const char *const labels[2] = {"dF/d(one length) vs central differences", "dF/d(one corner angle) vs central differences"};
    for (int t = 0; t < 2; ++t) {
        memset(d, 0, sizeof(double) * (size_t)nv);
        d[idx[t]] = t == 0 ? lrho : 1;
        /* one length: 3.7e-7, 6.4e-8, 1.9e-7 for h = 1e-5, 1e-6, 1e-7 (truncation, then round-off) */
        fd = central(preserve_fn, k.pv, q, d, nv, 1e-6);
        CS_CHECK_REL(labels[t], fabs(g[idx[t]] * d[idx[t]] - fd) / fabs(fd), 2e-7);
    }
    cs_free(q), cs_free(g), cs_free(d);
    kit_design_free(&k);
}

/* A design whose flat assembly buckles: c10 of the example kits (examples/kit/designs) at a q̃ of the
 * 12-part kit's stages where its rest solve converged onto a saddle (tests/data/kit/c10_buckling.txt:
 * per entry the warm start's q̃ and the evaluated one). Reached from the warm start, the evaluation
 * follows the buckled branch (a branch switch, a stable rest state) instead of failing, and dF/dq̃ there
 * (the adjoint through the buckled equilibrium) matches central differences of solves from it. */
static void kit_buckled_rest_state_is_followed_and_differentiated(void **state)
{
    (void)state;
    kit_design_fixture k;
    kit_design_load(&k, "examples/kit/designs/c10.json");
    int64_t nv = cs_kit_rational_nvars(k.r), n = 0;
    FILE *fp = fopen(KIT_DATA "c10_buckling.txt", "r");
    assert_non_null(fp);
    assert_int_equal(fscanf(fp, "%lld", (long long *)&n), 1);
    assert_int_equal(n, nv);
    double *warm = cs_malloc(sizeof(double) * 4 * (size_t)nv), *q = warm + nv, *g = q + nv, *d = g + nv;
    for (int64_t i = 0; i < nv; ++i) assert_int_equal(fscanf(fp, "%lf %lf", &warm[i], &q[i]), 2);
    fclose(fp);
    cs_error err;
    cs_status st = cs_kit_preserve_reach(k.pv, warm, NULL, &err);
    if (st != CS_OK) fail_msg("the warm start: %s", err.message);
    int64_t b0 = cs_kit_preserve_branch_switches(k.pv);
    cs_kit_preserve_eval ev;
    st = cs_kit_preserve_evaluate(k.pv, q, &ev, NULL, &err);
    if (st != CS_OK) fail_msg("the buckling q~: %s", err.message);
    printf("    %lld branch switch(es); F %.6g, rest energy %.3g J\n", (long long)(cs_kit_preserve_branch_switches(k.pv) - b0),
           ev.F, ev.rest_energy);
    assert_true(cs_kit_preserve_branch_switches(k.pv) > b0);
    cs_kit_preserve_follow(k.pv, false);
    assert_int_equal(cs_kit_preserve_evaluate(k.pv, q, &ev, g, &err), CS_OK);
    cs_test_rng rng = {23};
    double an = 0;
    const cs_kit_element *el = cs_kit_rational_elements(k.r);
    for (int64_t i = 0; i < cs_kit_rational_nelements(k.r); ++i)
        for (int a = 0; a < cs_kit_kind_size(el[i].kind); ++a)
            d[el[i].var + a] = cs_test_uniform(&rng, -1, 1) * (el[i].kind == CS_KIT_ANGULAR ? 1 : 0.04);
    for (int64_t i = 0; i < nv; ++i) an += g[i] * d[i];
    /* 2.2e-8 with h = 1e-6 */
    double fd = central(preserve_fn, k.pv, q, d, nv, 1e-6);
    CS_CHECK_REL("dF/dq~ at the buckled rest state vs central differences", fabs(an - fd) / fabs(fd), 2e-7);
    cs_free(warm);
    kit_design_free(&k);
}

/* The initial q̃ of n rationalizations one after another (q, el: their total sizes) and their elements
 * projected onto 6 linear, 2 end and 4 angular parts. */
static cs_kit_projection *concat_projection(int n, cs_kit_rational *const *r, double *q, cs_kit_element *el)
{
    int64_t v0 = 0, e0 = 0;
    for (int i = 0; i < n; ++i) {
        memcpy(q + v0, cs_kit_rational_q0(r[i]), sizeof(double) * (size_t)cs_kit_rational_nvars(r[i]));
        for (int64_t j = 0; j < cs_kit_rational_nelements(r[i]); ++j)
            el[e0 + j] = cs_kit_rational_elements(r[i])[j], el[e0 + j].var += v0;
        v0 += cs_kit_rational_nvars(r[i]), e0 += cs_kit_rational_nelements(r[i]);
    }
    cs_kit_projection_def pd = cs_kit_projection_def_default();
    pd.nparts[CS_KIT_LINEAR] = 6, pd.nparts[CS_KIT_END] = 2, pd.nparts[CS_KIT_ANGULAR] = 4;
    cs_error err;
    cs_kit_projection *pr = cs_kit_projection_create(v0, e0, el, &pd, &err);
    assert_non_null(pr);
    double P;
    assert_int_equal(cs_kit_projection_solve(pr, q, &P, &err), CS_OK);
    return pr;
}

/* Two designs sharing a kit: their q̃ concatenated, projected onto 6 linear, 2 end and 4 angular parts. */
typedef struct kit_pair {
    kit_design_fixture d[2];
    cs_kit_preserve *pv[2];
    cs_kit_element *el;
    double *q;
    int64_t nv, nel;
    cs_kit_projection *pr;
    cs_kit_opt *o;
} kit_pair;

static void kit_pair_load(kit_pair *k, const cs_kit_opt_def *def)
{
    kit_design_load(&k->d[0], KIT_DATA "lattice_mobius20.json");
    kit_design_load(&k->d[1], KIT_DATA "lattice_mobius35.json");
    k->nv = k->nel = 0;
    for (int i = 0; i < 2; ++i)
        k->nv += cs_kit_rational_nvars(k->d[i].r), k->nel += cs_kit_rational_nelements(k->d[i].r), k->pv[i] = k->d[i].pv;
    k->q = cs_malloc(sizeof(double) * (size_t)k->nv), k->el = cs_malloc(sizeof *k->el * (size_t)k->nel);
    cs_kit_rational *r[2] = {k->d[0].r, k->d[1].r};
    k->pr = concat_projection(2, r, k->q, k->el);
    cs_error err;
    k->o = cs_kit_opt_create(2, k->pv, k->pr, k->q, def, &err);
    if (!k->o) fail_msg("cs_kit_opt_create: %s", err.message);
}

static void kit_pair_free(kit_pair *k)
{
    cs_kit_opt_destroy(&k->o);
    cs_kit_projection_destroy(&k->pr);
    for (int i = 0; i < 2; ++i) kit_design_free(&k->d[i]);
    cs_free(k->q), cs_free(k->el);
}

static cs_status stage1_fn(void *ctx, const double *x, double *f)
{
    cs_error err;
    return cs_kit_opt_stage1_eval(ctx, x, f, NULL, NULL, NULL, &err);
}

static cs_status stage2_fn(void *ctx, const double *x, double *f)
{
    cs_error err;
    return cs_kit_opt_stage2_eval(ctx, x, f, NULL, &err);
}

/* dJ/dq̃ of stage 1 (Σ F + P̃ at the fixed assignment) and dJ/dv of stage 2 (Σ F at the parts, mirrored
 * where assigned) against central differences of full solves from the same warm start, along random
 * directions in the optimizer's units (lengths in l_ρ, angles in rad). */
static void kit_stage_gradients_match_finite_differences(void **state)
{
    (void)state;
    kit_pair k;
    cs_kit_opt_def def = cs_kit_opt_def_default();
    kit_pair_load(&k, &def);
    cs_kit_opt_follow(k.o, false);
    double lrho = cs_kit_projection_length_scale(k.pr);
    int64_t nv = k.nv, nval = cs_kit_projection_nvalues(k.pr);
    double *q = cs_malloc(sizeof(double) * (size_t)nv), *g = cs_malloc(sizeof(double) * (size_t)nv),
           *d = cs_malloc(sizeof(double) * (size_t)nv), *lo = cs_malloc(sizeof(double) * (size_t)nv),
           *hi = cs_malloc(sizeof(double) * (size_t)nv);
    cs_test_rng rng = {5};
    cs_kit_opt_bounds(k.o, lo, hi);
    for (int64_t i = 0; i < nv; ++i) {
        q[i] = k.q[i] * (1 + cs_test_uniform(&rng, -0.01, 0.01));
        assert_true(lo[i] <= k.q[i] && k.q[i] <= hi[i]);
    }
    double J, F, P, an = 0;
    cs_error err;
    assert_int_equal(cs_kit_opt_stage1_eval(k.o, q, &J, &F, &P, g, &err), CS_OK);
    printf("    stage 1 at a perturbed q~: J %.6g = F %.6g + P %.6g\n", J, F, P);
    assert_true(P > 5e-4 * J);
    for (int64_t i = 0; i < nv; ++i) d[i] = cs_test_uniform(&rng, -1, 1) * (lo[i] < 0 ? 1 : lrho), an += g[i] * d[i];
    double fd = central(stage1_fn, k.o, q, d, nv, 1e-7);
    CS_CHECK_REL("stage 1 dJ/dq~ vs central differences", fabs(an - fd) / fabs(fd), 2e-8);
    double *v = cs_malloc(sizeof(double) * (size_t)nval), *gv = cs_malloc(sizeof(double) * (size_t)nval),
           *dv = cs_malloc(sizeof(double) * (size_t)nval);
    cs_kit_projection_values(k.pr, v);
    for (int64_t i = 0; i < nval; ++i) v[i] *= 1 + cs_test_uniform(&rng, -0.005, 0.005);
    /* the parts realized directly do not reach their rest equilibrium from the start in 200 Newton
     * iterations (docs/kit.md "Known limitation"; each evaluation then walks there by continuation):
     * move the warm starts there first, so that the differences below are single solves */
    cs_kit_opt_follow(k.o, true);
    cs_kit_projection_realize(k.pr, v, q, q);
    int64_t v0 = 0;
    for (int i = 0; i < 2; ++i) {
        int steps = 0;
        assert_int_equal(cs_kit_preserve_reach(k.pv[i], q + v0, &steps, &err), CS_OK);
        printf("    design %d: the parts reached in %d evaluations\n", i + 1, steps);
        v0 += cs_kit_rational_nvars(k.d[i].r);
    }
    cs_kit_opt_follow(k.o, false);
    cs_status st2 = cs_kit_opt_stage2_eval(k.o, v, &J, gv, &err);
    if (st2 != CS_OK) fail_msg("stage 2: %s", err.message);
    printf("    stage 2 at perturbed parts: J %.6g\n", J);
    int64_t nang = cs_kit_projection_nparts(k.pr, CS_KIT_ANGULAR);
    an = 0;
    for (int64_t i = 0; i < nval; ++i) dv[i] = cs_test_uniform(&rng, -1, 1) * (i >= nval - nang ? 1 : lrho), an += gv[i] * dv[i];
    fd = central(stage2_fn, k.o, v, dv, nval, 1e-7);
    CS_CHECK_REL("stage 2 dJ/dv vs central differences", fabs(an - fd) / fabs(fd), 2e-8);
    cs_free(q), cs_free(g), cs_free(d), cs_free(lo), cs_free(hi), cs_free(v), cs_free(gv), cs_free(dv);
    kit_pair_free(&k);
}

/* The gradual snap (cs_kit_design_reach_in): the parts, perturbed, reached from stage 1's q̃ in at least
 * four steps, ending with the warm start at the parts' q̃ bitwise and F there as a fresh evaluation from
 * that warm start gives; fewer than one step is refused. */
static void kit_gradual_snap_reaches_the_parts_exactly(void **state)
{
    (void)state;
    kit_pair k;
    cs_kit_opt_def def = cs_kit_opt_def_default();
    kit_pair_load(&k, &def);
    int64_t nval = cs_kit_projection_nvalues(k.pr);
    double *q = cs_malloc(sizeof(double) * (size_t)k.nv), *v = cs_malloc(sizeof(double) * (size_t)nval);
    cs_kit_projection_values(k.pr, v);
    cs_test_rng rng = {17};
    for (int64_t i = 0; i < nval; ++i) v[i] *= 1 + cs_test_uniform(&rng, -0.005, 0.005);
    cs_kit_projection_realize(k.pr, v, k.q, q);
    cs_error err;
    int64_t v0 = 0;
    for (int i = 0; i < 2; ++i) {
        cs_kit_design d = cs_kit_preserve_design(k.pv[i]);
        int64_t n = cs_kit_rational_nvars(k.d[i].r);
        int steps = 0;
        assert_int_equal(cs_kit_design_reach_in(d, q + v0, 0, &steps, &err), CS_ERR_INVALID);
        assert_int_equal(cs_kit_design_reach_in(d, q + v0, 4, &steps, &err), CS_OK);
        printf("    design %d: the parts reached in %d evaluations\n", i + 1, steps);
        assert_true(steps >= 4);
        assert_memory_equal(d.family->warm_q(d.self), q + v0, sizeof(double) * (size_t)n);
        cs_kit_preserve_eval a, b;
        cs_kit_preserve_follow(k.pv[i], false);
        assert_int_equal(cs_kit_preserve_evaluate(k.pv[i], q + v0, &a, NULL, &err), CS_OK);
        assert_int_equal(cs_kit_preserve_evaluate(k.pv[i], q + v0, &b, NULL, &err), CS_OK);
        CS_CHECK_REL("F at the reached parts, evaluated again from there", fabs(a.F - b.F) / a.F, 1e-12);
        assert_true(a.newton_iterations <= 2);
        cs_kit_preserve_follow(k.pv[i], true);
        v0 += n;
    }
    cs_free(q), cs_free(v);
    kit_pair_free(&k);
}

/* Stage 1 as a continuation in w_c (docs/kit.md "Stage 1"): three rounds of five iterations each, w_c
 * multiplied by 10 between them; the rows say each iterate's weight (the last round's 100 w_c), w_c
 * is restored afterwards, and the elements end nearer their parts (P̃ / w_c) than after the same
 * iterations at the first weight. */
typedef struct rows_seen {
    double weight[64];
    int64_t iteration[64];
    int n;
} rows_seen;

static bool record_row(void *ctx, const cs_kit_opt_row *row)
{
    rows_seen *r = ctx;
    if (r->n < 64) r->weight[r->n] = row->weight, r->iteration[r->n] = row->iteration, r->n++;
    return true;
}

static double stage1_fit(int rounds, rows_seen *seen, double *w_end)
{
    kit_pair k;
    cs_kit_opt_def def = cs_kit_opt_def_default();
    def.weight_rounds = rounds, def.weight_growth = 10, def.on_iteration = record_row, def.ctx = seen;
    kit_pair_load(&k, &def);
    cs_kit_projection_set_weight(k.pr, 1000); /* the command's default w_c */
    double w0 = cs_kit_projection_weight(k.pr), P;
    cs_opt_report rep;
    cs_error err;
    cs_status st = cs_kit_opt_stage1(k.o, k.q, 15, &rep, &err);
    if (st < CS_OK) fail_msg("stage 1: %s", err.message);
    assert_true(rep.iterations <= 15);
    assert_int_equal(cs_kit_projection_fixed(k.pr, k.q, &P, NULL, &err), CS_OK);
    *w_end = cs_kit_projection_weight(k.pr) / w0;
    double fit = P / w0;
    kit_pair_free(&k);
    return fit;
}

static void kit_stage1_rounds_raise_the_projection_weight(void **state)
{
    (void)state;
    rows_seen one = {0}, three = {0};
    double w1, w3;
    double fit1 = stage1_fit(1, &one, &w1), fit3 = stage1_fit(3, &three, &w3);
    assert_true(w1 == 1 && w3 == 1);
    assert_true(three.n >= 4);
    double w = three.weight[0];
    int changes = 0;
    for (int i = 1; i < three.n; ++i) {
        assert_true(three.iteration[i] >= three.iteration[i - 1]);
        assert_true(three.weight[i] == three.weight[i - 1] || three.weight[i] == 10 * three.weight[i - 1]);
        changes += three.weight[i] != three.weight[i - 1];
    }
    assert_int_equal(changes, 2);
    assert_true(three.weight[three.n - 1] == 100 * w && one.weight[one.n - 1] == w);
    printf("    unweighted projection energy after 15 iterations: one round %.6g, three rounds %.6g\n", fit1, fit3);
    assert_true(fit3 < 0.2 * fit1);
}

/* Two designs on two threads give the bits of one thread: J and dJ/dq̃ of stage 1 at a perturbed q̃
 * (the sum in design order) and a few stage-1 iterations (the same path, so the same warm starts
 * are accepted); then the same pair as two processes (two threads here, each holding every design,
 * gathering through shared memory) evaluates J and its gradient with the same bits and measures every
 * design alike (cshell/kit.h design note "designs at once"). */
typedef struct fake_world {
    pthread_barrier_t barrier;
    double *buf[2];
} fake_world;

typedef struct fake_rank {
    fake_world *w;
    int rank;
    cs_kit_opt *o;
    const double *q;
    double J, *g;
    cs_kit_preserve_eval ev[2];
    bool ok[2];
    cs_status st, measured;
    double *qs; /* own_rank_run: stage 1 from here (in/out) */
    cs_opt_report rep;
    cs_status staged;
} fake_rank;

static cs_status fake_gather(void *ctx, double *buf, const int64_t *count, const int64_t *displ, cs_error *err)
{
    (void)err;
    fake_rank *r = ctx;
    int other = 1 - r->rank;
    r->w->buf[r->rank] = buf;
    pthread_barrier_wait(&r->w->barrier);
    memcpy(buf + displ[other], r->w->buf[other] + displ[other], sizeof(double) * (size_t)count[other]);
    pthread_barrier_wait(&r->w->barrier);
    return CS_OK;
}

static void *fake_rank_run(void *arg)
{
    fake_rank *r = arg;
    cs_error err;
    r->st = cs_kit_opt_stage1_eval(r->o, r->q, &r->J, NULL, NULL, r->g, &err);
    cs_kit_opt_follow(r->o, true);
    r->measured = cs_kit_opt_measure(r->o, r->q, r->ev, r->ok, &err);
    return NULL;
}

/* J and its gradient at q, then (following) 3 iterations of stage 1 from qs and the designs measured
 * at its result. */
static void *own_rank_run(void *arg)
{
    fake_rank *r = arg;
    cs_error err;
    r->st = cs_kit_opt_stage1_eval(r->o, r->q, &r->J, NULL, NULL, r->g, &err);
    cs_kit_opt_follow(r->o, true);
    r->staged = cs_kit_opt_stage1(r->o, r->qs, 3, &r->rep, &err);
    r->measured = cs_kit_opt_measure(r->o, r->qs, r->ev, r->ok, &err);
    return NULL;
}

/* The blocks of cs_kit_parallel_block: contiguous, in order, covering the designs, sizes within one. */
static void kit_parallel_blocks_split_the_designs(void **state)
{
    (void)state;
    for (int nprocs = 1; nprocs <= 5; ++nprocs)
        for (int nd = 0; nd <= 7; ++nd) {
            cs_kit_parallel par = {.threads = 1, .rank = 0, .nprocs = nprocs};
            int next = 0, lo = nd, hi = 0;
            for (int p = 0; p < nprocs; ++p) {
                int a, b;
                cs_kit_parallel_block(&par, nd, p, &a, &b);
                assert_int_equal(a, next);
                assert_true(b >= a);
                lo = b - a < lo ? b - a : lo, hi = b - a > hi ? b - a : hi, next = b;
            }
            assert_int_equal(next, nd);
            assert_true(hi - lo <= 1);
        }
}

/* cs_kit_parallel_designs on two fake processes: each runs its block's jobs, both then hold every
 * design's numbers and the first failing design's status and message. */
typedef struct share_rank {
    fake_rank fr; /* (its w, rank for fake_gather) */
    double buf[256];
    int64_t off[4];
    cs_status st;
    cs_error err;
    int calls;
} share_rank;

static cs_status share_job(void *ctx, int k, double *values, cs_error *err)
{
    share_rank *r = ctx;
    r->calls++;
    values[0] = 10 * k + 1, values[1] = r->fr.rank;
    return k == 2 ? cs_error_set(err, CS_ERR_INVALID, "design %d refused", k) : CS_OK;
}

static void *share_rank_run(void *arg)
{
    share_rank *r = arg;
    cs_kit_parallel par = {.threads = 1, .rank = r->fr.rank, .nprocs = 2, .gather = fake_gather, .ctx = &r->fr};
    r->st = cs_kit_parallel_designs(&par, 3, share_job, r, r->buf, r->off, &r->err);
    return NULL;
}

static void kit_parallel_designs_share_numbers_and_failures(void **state)
{
    (void)state;
    fake_world w;
    pthread_barrier_init(&w.barrier, NULL, 2);
    share_rank r[2];
    memset(r, 0, sizeof r);
    int64_t size[3] = {2, 2, 2};
    for (int i = 0; i < 2; ++i) {
        r[i].fr.w = &w, r[i].fr.rank = i;
        int64_t n = cs_kit_parallel_layout(3, size, r[i].off);
        assert_true(n <= 256 && n >= 6);
    }
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, share_rank_run, &r[1]), 0);
    share_rank_run(&r[0]);
    pthread_join(t, NULL);
    pthread_barrier_destroy(&w.barrier);
    assert_int_equal(r[0].calls, 1), assert_int_equal(r[1].calls, 2); /* blocks [0, 1) and [1, 3) */
    for (int i = 0; i < 2; ++i) {
        assert_int_equal(r[i].st, CS_ERR_INVALID);
        assert_string_equal(r[i].err.message, "design 2 refused");
        for (int k = 0; k < 3; ++k) {
            const double *v = cs_kit_parallel_values(r[i].buf, r[i].off, k);
            assert_true(v[0] == 10 * k + 1 && v[1] == (k == 0 ? 0 : 1));
        }
    }
}

/* Two processes each holding only its own design (the other's cs_kit_design_elsewhere: its
 * rationalization alone) give the serial bits of J and dJ/dq̃, take stage 1's serial path without
 * sharing any warm start, and measure both designs alike; the design a process does not hold is
 * never solved there. */
static void kit_processes_with_only_their_designs_give_the_serial_bits(void **state)
{
    (void)state;
    kit_pair a, b, c;
    cs_kit_opt_def def = cs_kit_opt_def_default();
    kit_pair_load(&a, &def), kit_pair_load(&b, &def), kit_pair_load(&c, &def);
    int64_t nv = a.nv;
    double *q = cs_malloc(sizeof(double) * (size_t)nv), *ga = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    double *g[2] = {ga + nv, ga + 2 * nv}, *qa = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    double *qs[2] = {qa + nv, qa + 2 * nv};
    cs_test_rng rng = {13};
    for (int64_t i = 0; i < nv; ++i) q[i] = a.q[i] * (1 + cs_test_uniform(&rng, -0.01, 0.01));
    memcpy(qa, a.q, sizeof(double) * (size_t)nv), memcpy(qs[0], a.q, sizeof(double) * (size_t)nv);
    memcpy(qs[1], a.q, sizeof(double) * (size_t)nv);
    double Ja;
    cs_error err;
    cs_kit_opt_follow(a.o, false);
    assert_int_equal(cs_kit_opt_stage1_eval(a.o, q, &Ja, NULL, NULL, ga, &err), CS_OK);
    cs_kit_opt_follow(a.o, true);
    cs_opt_report ra;
    assert_true(cs_kit_opt_stage1(a.o, qa, 3, &ra, &err) >= CS_OK);
    cs_kit_preserve_eval eva[2];
    bool oka[2];
    assert_int_equal(cs_kit_opt_measure(a.o, qa, eva, oka, &err), CS_OK);
    fake_world w;
    pthread_barrier_init(&w.barrier, NULL, 2);
    fake_rank r[2] = {{.w = &w, .rank = 0, .q = q, .g = g[0], .qs = qs[0]},
                      {.w = &w, .rank = 1, .q = q, .g = g[1], .qs = qs[1]}};
    kit_pair *pairs[2] = {&b, &c};
    int64_t solves[2][2];
    for (int i = 0; i < 2; ++i) {
        cs_kit_opt_destroy(&pairs[i]->o);
        def.parallel = (cs_kit_parallel){.threads = 1, .rank = i, .nprocs = 2, .gather = fake_gather, .ctx = &r[i],
                                         .own_designs = true};
        cs_kit_design des[2];
        for (int k = 0; k < 2; ++k)
            des[k] = k == i ? cs_kit_preserve_design(pairs[i]->pv[k]) : cs_kit_design_elsewhere(pairs[i]->d[k].r);
        /* the designs elsewhere are exactly those outside the block */
        cs_kit_design wrong[2] = {des[1 - i], des[i]};
        wrong[i] = cs_kit_design_elsewhere(pairs[i]->d[i].r);
        assert_null(cs_kit_opt_create_designs(2, wrong, pairs[i]->pr, pairs[i]->q, &def, &err));
        assert_int_equal(err.status, CS_ERR_INVALID);
        def.parallel.own_designs = false; /* (then no design may be elsewhere) */
        assert_null(cs_kit_opt_create_designs(2, des, pairs[i]->pr, pairs[i]->q, &def, &err));
        def.parallel.own_designs = true;
        pairs[i]->o = cs_kit_opt_create_designs(2, des, pairs[i]->pr, pairs[i]->q, &def, &err);
        assert_non_null(pairs[i]->o);
        cs_kit_opt_follow(pairs[i]->o, false);
        r[i].o = pairs[i]->o;
        for (int k = 0; k < 2; ++k) cs_kit_preserve_solve_stats(pairs[i]->pv[k], &solves[i][k], NULL);
    }
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, own_rank_run, &r[1]), 0);
    own_rank_run(&r[0]);
    pthread_join(t, NULL);
    pthread_barrier_destroy(&w.barrier);
    printf("    J as two processes of one design each: %.17g, %.17g (serial %.17g); stage 1: %.17g, %.17g (serial "
           "%.17g)\n", r[0].J, r[1].J, Ja, r[0].rep.f, r[1].rep.f, ra.f);
    for (int i = 0; i < 2; ++i) {
        assert_int_equal(r[i].st, CS_OK);
        assert_true(r[i].staged >= CS_OK);
        assert_int_equal(r[i].measured, CS_OK);
        assert_memory_equal(&r[i].J, &Ja, sizeof Ja);
        assert_memory_equal(g[i], ga, sizeof(double) * (size_t)nv);
        assert_int_equal(r[i].rep.evaluations, ra.evaluations);
        assert_memory_equal(&r[i].rep.f, &ra.f, sizeof ra.f);
        assert_memory_equal(qs[i], qa, sizeof(double) * (size_t)nv);
        for (int k = 0; k < 2; ++k) {
            assert_true(r[i].ok[k] && oka[k]);
            assert_memory_equal(&r[i].ev[k].F, &eva[k].F, sizeof(double));
            assert_memory_equal(&r[i].ev[k].deviation, &eva[k].deviation, sizeof(double));
            int64_t now;
            cs_kit_preserve_solve_stats(pairs[i]->pv[k], &now, NULL);
            if (k == i) assert_true(now > solves[i][k]);
            else assert_int_equal(now, solves[i][k]);
        }
    }
    cs_free(q), cs_free(ga), cs_free(qa);
    kit_pair_free(&a), kit_pair_free(&b), kit_pair_free(&c);
}

static void kit_threads_and_processes_give_the_serial_bits(void **state)
{
    (void)state;
    kit_pair a, b;
    cs_kit_opt_def def = cs_kit_opt_def_default();
    kit_pair_load(&a, &def);
    def.parallel.threads = 2;
    kit_pair_load(&b, &def);
    int64_t nv = a.nv;
    double *q = cs_malloc(sizeof(double) * (size_t)nv), *ga = cs_malloc(sizeof(double) * (size_t)nv),
           *gb = cs_malloc(sizeof(double) * (size_t)nv), *g1 = cs_malloc(sizeof(double) * (size_t)nv);
    cs_test_rng rng = {11};
    for (int64_t i = 0; i < nv; ++i) q[i] = a.q[i] * (1 + cs_test_uniform(&rng, -0.01, 0.01));
    double Ja, Jb;
    cs_error err;
    cs_kit_opt_follow(a.o, false), cs_kit_opt_follow(b.o, false);
    assert_int_equal(cs_kit_opt_stage1_eval(a.o, q, &Ja, NULL, NULL, ga, &err), CS_OK);
    assert_int_equal(cs_kit_opt_stage1_eval(b.o, q, &Jb, NULL, NULL, gb, &err), CS_OK);
    printf("    J at a perturbed q~: %.17g (1 thread), %.17g (2 threads)\n", Ja, Jb);
    assert_memory_equal(&Ja, &Jb, sizeof Ja);
    assert_memory_equal(ga, gb, sizeof(double) * (size_t)nv);
    cs_kit_opt_follow(a.o, true), cs_kit_opt_follow(b.o, true);
    cs_opt_report ra, rb;
    double *qa = cs_malloc(sizeof(double) * (size_t)nv), *qb = cs_malloc(sizeof(double) * (size_t)nv);
    memcpy(qa, a.q, sizeof(double) * (size_t)nv), memcpy(qb, b.q, sizeof(double) * (size_t)nv);
    assert_true(cs_kit_opt_stage1(a.o, qa, 3, &ra, &err) >= CS_OK);
    assert_true(cs_kit_opt_stage1(b.o, qb, 3, &rb, &err) >= CS_OK);
    printf("    stage 1, 3 iterations: J %.17g (1 thread, %lld evaluations), %.17g (2 threads, %lld)\n", ra.f,
           (long long)ra.evaluations, rb.f, (long long)rb.evaluations);
    assert_int_equal(ra.evaluations, rb.evaluations);
    assert_memory_equal(&ra.f, &rb.f, sizeof ra.f);
    assert_memory_equal(qa, qb, sizeof(double) * (size_t)nv);
    assert_true(memcmp(qa, a.q, sizeof(double) * (size_t)nv) != 0);
    /* the serial J at a new q̃ from the warm starts both now hold, then as two processes */
    for (int64_t i = 0; i < nv; ++i) q[i] = qa[i] * (1 + cs_test_uniform(&rng, -0.005, 0.005));
    cs_kit_opt_follow(a.o, false);
    assert_int_equal(cs_kit_opt_stage1_eval(a.o, q, &Ja, NULL, NULL, ga, &err), CS_OK);
    cs_kit_opt_follow(a.o, true);
    fake_world w;
    pthread_barrier_init(&w.barrier, NULL, 2);
    fake_rank r[2] = {{.w = &w, .rank = 0, .q = q, .g = g1}, {.w = &w, .rank = 1, .q = q, .g = gb}};
    kit_pair *pairs[2] = {&a, &b};
    for (int i = 0; i < 2; ++i) {
        cs_kit_opt_destroy(&pairs[i]->o);
        def.parallel = (cs_kit_parallel){.threads = 1, .rank = i, .nprocs = 2, .gather = fake_gather, .ctx = &r[i]};
        pairs[i]->o = cs_kit_opt_create(2, pairs[i]->pv, pairs[i]->pr, pairs[i]->q, &def, &err);
        assert_non_null(pairs[i]->o);
        cs_kit_opt_follow(pairs[i]->o, false);
        r[i].o = pairs[i]->o;
    }
    pthread_t t;
    assert_int_equal(pthread_create(&t, NULL, fake_rank_run, &r[1]), 0);
    fake_rank_run(&r[0]);
    pthread_join(t, NULL);
    pthread_barrier_destroy(&w.barrier);
    assert_int_equal(r[0].st, CS_OK), assert_int_equal(r[1].st, CS_OK);
    printf("    J as two processes: %.17g, %.17g (serial %.17g)\n", r[0].J, r[1].J, Ja);
    assert_memory_equal(&r[0].J, &Ja, sizeof Ja), assert_memory_equal(&r[1].J, &Ja, sizeof Ja);
    assert_memory_equal(g1, ga, sizeof(double) * (size_t)nv), assert_memory_equal(gb, ga, sizeof(double) * (size_t)nv);
    assert_int_equal(r[0].measured, CS_OK), assert_int_equal(r[1].measured, CS_OK);
    for (int k = 0; k < 2; ++k) {
        assert_true(r[0].ok[k] && r[1].ok[k]);
        assert_memory_equal(&r[0].ev[k].F, &r[1].ev[k].F, sizeof(double));
        assert_memory_equal(&r[0].ev[k].deviation, &r[1].ev[k].deviation, sizeof(double));
    }
    /* every process now holds every design's warm start: the rest states agree bitwise */
    for (int k = 0; k < 2; ++k) {
        assert_int_equal(cs_kit_preserve_restore(a.pv[k], false, &err), CS_OK);
        assert_int_equal(cs_kit_preserve_restore(b.pv[k], false, &err), CS_OK);
        cs_linkage *la = cs_kit_rational_linkage(a.d[k].r), *lb = cs_kit_rational_linkage(b.d[k].r);
        assert_memory_equal(cs_linkage_state(la), cs_linkage_state(lb), sizeof(double) * (size_t)cs_linkage_nvars(la));
    }
    cs_free(q), cs_free(ga), cs_free(gb), cs_free(g1), cs_free(qa), cs_free(qb);
    kit_pair_free(&a), kit_pair_free(&b);
}

/* ---------------------------------------------------------------------------------- */
/* Projection onto an existing kit (thesis §5.8) */

/* Whether every element of out is exactly its assigned part of v (mirrored where assigned), and the
 * assigned part the nearest in ρ (both orientations) at q. */
static void check_snapped(const cs_kit_projection *pr, int64_t n, const cs_kit_element *el, const double *q,
                          const double *out, const double *v)
{
    const int64_t *c = cs_kit_projection_assignment(pr);
    const bool *m = cs_kit_projection_mirrored(pr);
    double lrho = cs_kit_projection_length_scale(pr);
    int64_t off[CS_KIT_NKINDS] = {0, 2 * cs_kit_projection_nparts(pr, CS_KIT_LINEAR), 0};
    off[2] = off[1] + cs_kit_projection_nparts(pr, CS_KIT_END);
    for (int64_t i = 0; i < n; ++i) {
        int d = cs_kit_kind_size(el[i].kind);
        const double *p = v + off[el[i].kind] + d * c[i], *o = out + el[i].var, *x = q + el[i].var;
        if (el[i].kind == CS_KIT_ANGULAR) assert_true(o[0] == (m[i] ? -p[0] : p[0]));
        else if (d == 1) assert_true(o[0] == p[0]);
        else assert_true(o[m[i]] == p[0] && o[1 - m[i]] == p[1]);
        double best = INFINITY, mine = NAN;
        for (int64_t j = 0; j < cs_kit_projection_nparts(pr, el[i].kind); ++j) {
            const double *pj = v + off[el[i].kind] + d * j;
            double r;
            if (el[i].kind == CS_KIT_ANGULAR) r = 0.5 * (pj[0] - fabs(x[0])) * (pj[0] - fabs(x[0]));
            else if (d == 1) r = 0.5 * (pj[0] - x[0]) * (pj[0] - x[0]) / (lrho * lrho);
            else {
                double a = (pj[0] - x[0]) * (pj[0] - x[0]) + (pj[1] - x[1]) * (pj[1] - x[1]);
                double b = (pj[1] - x[0]) * (pj[1] - x[0]) + (pj[0] - x[1]) * (pj[0] - x[1]);
                r = 0.5 * fmin(a, b) / (lrho * lrho);
            }
            best = fmin(best, r);
            if (j == c[i]) mine = r;
        }
        assert_true(mine <= best * (1 + 1e-12) + 1e-300);
    }
}

/* Projection onto fixed parts (random elements onto another random set's kit): the kit's values stay
 * bit for bit through solve, refine and the fixed-assignment energy, every element snaps exactly
 * onto its nearest part, ∂P/∂q̃ at the fixed parts against central differences, refused inputs. */
static void kit_project_keeps_the_kit_parts(void **state)
{
    (void)state;
    cs_test_rng rng = {41};
    elem_set a, b;
    random_elements(&a, &rng, 40, 10, 30, 0.05, 0.4, 2.5);
    random_elements(&b, &rng, 30, 8, 20, 0.04, 0.45, 2.8);
    cs_kit_projection *kit = make_projection(&a, 5, 2, 4, 3);
    double P, v[32], w[32], dq[400], out[400];
    cs_error err;
    assert_int_equal(cs_kit_projection_solve(kit, a.q, &P, &err), CS_OK);
    int64_t nval = cs_kit_projection_nvalues(kit), nparts[CS_KIT_NKINDS];
    cs_kit_projection_values(kit, v);
    for (int k = 0; k < CS_KIT_NKINDS; ++k) nparts[k] = cs_kit_projection_nparts(kit, (cs_kit_kind)k);
    double lrho = cs_kit_projection_length_scale(kit);
    cs_kit_projection *pr = cs_kit_project_create(b.nv, b.n, b.el, nparts, v, lrho, 10, b.q, &err);
    if (!pr) fail_msg("%s", err.message);
    assert_true(cs_kit_projection_fixed_parts(pr) && !cs_kit_projection_fixed_parts(kit));
    assert_true(cs_kit_projection_length_scale(pr) == lrho);
    cs_kit_projection_apply(pr, b.q, out);
    check_snapped(pr, b.n, b.el, b.q, out, v);
    for (int64_t i = 0; i < b.nv; ++i) dq[i] = cs_test_uniform(&rng, -1, 1), b.q[i] += 0.02 * dq[i] * (b.q[i] > 0 ? 1 : -1);
    int64_t changed = 0;
    assert_int_equal(cs_kit_projection_refine(pr, b.q, &P, &changed, &err), CS_OK);
    printf("    refined at a moved q~: %lld assignments and orientations changed\n", (long long)changed);
    cs_kit_projection_apply(pr, b.q, out);
    check_snapped(pr, b.n, b.el, b.q, out, v);
    /* ∂P/∂q̃ at the kit's parts: nothing of the parts' variation to drop, P is not at its part optimum */
    check_projection_gradient(pr, b.q, b.nv, &rng, "dP/dq~ at fixed parts vs central differences", 1e-9);
    cs_kit_projection_values(pr, w);
    assert_memory_equal(v, w, sizeof(double) * (size_t)nval);
    cs_kit_projection_destroy(&pr);
    /* refused: an unsorted linear part; no length scale; a solve before the parts; no end parts */
    double t = v[0];
    v[0] = v[1] + 0.01;
    assert_null(cs_kit_project_create(b.nv, b.n, b.el, nparts, v, lrho, 1, b.q, &err));
    assert_non_null(strstr(err.message, "not sorted"));
    v[0] = t;
    assert_null(cs_kit_project_create(b.nv, b.n, b.el, nparts, v, 0, 1, b.q, &err));
    assert_non_null(strstr(err.message, "fixed parts"));
    cs_kit_projection_def def = cs_kit_projection_def_default();
    def.fixed_parts = true, def.length_scale = lrho;
    pr = cs_kit_projection_create(b.nv, b.n, b.el, &def, &err);
    assert_non_null(pr);
    assert_int_equal(cs_kit_projection_solve(pr, b.q, &P, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "not been given"));
    cs_kit_projection_destroy(&pr);
    nparts[CS_KIT_END] = 0;
    assert_null(cs_kit_project_create(b.nv, b.n, b.el, nparts, v, lrho, 1, b.q, &err));
    assert_non_null(strstr(err.message, "end part"));
    cs_kit_projection_destroy(&kit);
}

/* One projection of lattice_mobius35 onto the kit: stage 1 for `iterations` with weight w, then the snap. */
typedef struct project_run {
    double F0, F1, Pt0, Pt1; /* Σ F and P̃ (P / w at w = 1) at the start and after stage 1 */
    double dev_start, dev_kit;
} project_run;

static cs_status stage1_terms(cs_kit_opt *o, const double *q, double *F)
{
    cs_error err;
    double J;
    return cs_kit_opt_stage1_eval(o, q, &J, F, NULL, NULL, &err);
}

static project_run project_once(kit_design_fixture *d, const int64_t nparts[], const double *v, double lrho, double w,
                                int iterations)
{
    project_run res;
    cs_kit_rational *r = d->r;
    int64_t nv = cs_kit_rational_nvars(r), n = cs_kit_rational_nelements(r), nval = 2 * nparts[0] + nparts[1] + nparts[2];
    const cs_kit_element *el = cs_kit_rational_elements(r);
    double *q = cs_malloc(sizeof(double) * (size_t)nv), *qk = cs_malloc(sizeof(double) * (size_t)nv),
           *vv = cs_malloc(sizeof(double) * (size_t)nval), P;
    memcpy(q, cs_kit_rational_q0(r), sizeof(double) * (size_t)nv);
    cs_error err;
    cs_kit_projection *pr = cs_kit_project_create(nv, n, el, nparts, v, lrho, w, q, &err);
    cs_kit_projection *unit = cs_kit_project_create(nv, n, el, nparts, v, lrho, 1, q, &err);
    assert_true(pr && unit);
    assert_int_equal(cs_kit_projection_fixed(unit, q, &res.Pt0, NULL, &err), CS_OK);
    cs_kit_opt_def def = cs_kit_opt_def_default();
    cs_kit_opt *o = cs_kit_opt_create(1, &d->pv, pr, q, &def, &err);
    assert_non_null(o);
    assert_int_equal(stage1_terms(o, q, &res.F0), CS_OK);
    cs_kit_preserve_eval ev;
    assert_int_equal(cs_kit_preserve_evaluate(d->pv, q, &ev, NULL, &err), CS_OK);
    res.dev_start = ev.deviation;
    cs_opt_report rep;
    cs_status st = cs_kit_project(o, pr, q, qk, iterations, &rep, &err);
    assert_true(st >= CS_OK);
    assert_int_equal(rep.iterations, iterations);
    cs_kit_projection_values(pr, vv);
    assert_memory_equal(v, vv, sizeof(double) * (size_t)nval);
    check_snapped(pr, n, el, q, qk, v);
    assert_int_equal(stage1_terms(o, q, &res.F1), CS_OK);
    assert_int_equal(cs_kit_projection_refine(unit, q, &P, NULL, &err), CS_OK);
    assert_int_equal(cs_kit_projection_fixed(unit, q, &res.Pt1, NULL, &err), CS_OK);
    assert_int_equal(cs_kit_preserve_reach(d->pv, qk, NULL, &err), CS_OK);
    assert_int_equal(cs_kit_preserve_evaluate(d->pv, qk, &ev, NULL, &err), CS_OK);
    res.dev_kit = ev.deviation;
    printf("    w_c = %g, %d iterations: F %.6g -> %.6g, P~ %.6g -> %.6g; deviation %.3g %% -> %.3g %% on the kit\n", w,
           iterations, res.F0, res.F1, res.Pt0, res.Pt1, 100 * res.dev_start, 100 * res.dev_kit);
    /* the warm starts back at the start for the next run */
    assert_int_equal(cs_kit_preserve_reach(d->pv, cs_kit_rational_q0(r), NULL, &err), CS_OK);
    cs_kit_opt_destroy(&o);
    cs_kit_projection_destroy(&pr), cs_kit_projection_destroy(&unit);
    cs_free(q), cs_free(qk), cs_free(vv);
    return res;
}

/* lattice_mobius35 projected onto a kit of lattice_mobius20 (6 linear, 2 end, 4 angular parts): the
 * kit's values never change and the result is made of its parts; with w_c = 0 stage 1 only lowers
 * Σ F (the unconstrained optimum's direction, P̃ not asked for), with w_c = 1000 it pulls the
 * elements towards their parts (P̃ lower than with w_c = 0 and than at the start). */
static void kit_project_onto_a_kit_of_another_design(void **state)
{
    (void)state;
    design_fixture f20;
    load_design(&f20, KIT_DATA "lattice_mobius20.json");
    cs_kit_rational *r20 = rationalize(&f20, 1e3);
    cs_kit_projection_def pd = cs_kit_projection_def_default();
    pd.nparts[CS_KIT_LINEAR] = 6, pd.nparts[CS_KIT_END] = 2, pd.nparts[CS_KIT_ANGULAR] = 4;
    cs_error err;
    cs_kit_projection *kit = cs_kit_projection_create(cs_kit_rational_nvars(r20), cs_kit_rational_nelements(r20),
                                                      cs_kit_rational_elements(r20), &pd, &err);
    double P, v[32];
    assert_int_equal(cs_kit_projection_solve(kit, cs_kit_rational_q0(r20), &P, &err), CS_OK);
    cs_kit_projection_values(kit, v);
    int64_t nparts[CS_KIT_NKINDS] = {6, 2, 4};
    double lrho = cs_kit_projection_length_scale(kit);
    kit_design_fixture d;
    kit_design_load(&d, KIT_DATA "lattice_mobius35.json");
    project_run free_run = project_once(&d, nparts, v, lrho, 0, 6);
    project_run pulled = project_once(&d, nparts, v, lrho, 1000, 6);
    assert_true(free_run.F1 < free_run.F0);
    assert_true(pulled.Pt1 < 0.97 * pulled.Pt0 && pulled.Pt1 < free_run.Pt1);
    assert_true(free_run.F1 < pulled.F1);
    kit_design_free(&d);
    cs_kit_projection_destroy(&kit);
    cs_kit_rational_destroy(&r20);
    free_design(&f20);
}

/* One kit of two structure families (cshell/kit.h design note "structure families"): a C-shell
 * (lattice_mobius20) and the orthogonal dome grid of examples/kit/ortho, their elements projected
 * together. Stage 1's J is the sum of each family's F plus P̃ (bitwise: each design evaluated on its
 * own from the same warm start), its gradient against central differences along a random direction,
 * and four iterations of stage 1 from the start (the first two steps rejected, too long) lower it by
 * a fifth or more. */
static bool last_row(void *ctx, const cs_kit_opt_row *row)
{
    *(cs_kit_opt_row *)ctx = *row;
    return true;
}

static void kit_stages_mix_structure_families(void **state)
{
    (void)state;
    kit_design_fixture c;
    kit_design_load(&c, KIT_DATA "lattice_mobius20.json");
    cs_error err;
    cs_ortho_file *of = cs_ortho_file_load("examples/kit/ortho/dome_grid.json", &err);
    if (!of) fail_msg("%s", err.message);
    cs_kit_ortho_def od = cs_ortho_file_def(of);
    cs_kit_ortho *g = cs_kit_ortho_create(cs_ortho_file_surface(of), &od, &err);
    if (!g) fail_msg("grid: %s", err.message);
    cs_kit_ortho_preserve_def gd = cs_kit_ortho_preserve_def_default();
    assert_int_equal(cs_kit_ortho_preserve_start(g, &gd, &err), CS_OK);
    cs_kit_ortho_preserve_follow(g, true);
    cs_kit_rational *r[2] = {c.r, cs_kit_ortho_rational(g)};
    int64_t n0 = cs_kit_rational_nvars(r[0]), nv = n0 + cs_kit_rational_nvars(r[1]);
    int64_t nel = cs_kit_rational_nelements(r[0]) + cs_kit_rational_nelements(r[1]);
    double *q = cs_malloc(sizeof(double) * 5 * (size_t)nv), *gr = q + nv, *d = gr + nv, *lo = d + nv, *hi = lo + nv;
    cs_kit_element *el = cs_malloc(sizeof *el * (size_t)nel);
    cs_kit_projection *pr = concat_projection(2, r, q, el);
    cs_kit_design des[2] = {cs_kit_preserve_design(c.pv), cs_kit_ortho_design(g)};
    printf("    designs: %s (%lld entries of q~), %s (%lld)\n", des[0].family->name, (long long)n0,
           des[1].family->name, (long long)(nv - n0));
    cs_kit_opt_def def = cs_kit_opt_def_default();
    cs_kit_opt_row row;
    def.on_iteration = last_row, def.ctx = &row;
    cs_kit_opt *o = cs_kit_opt_create_designs(2, des, pr, q, &def, &err);
    if (!o) fail_msg("stages: %s", err.message);
    cs_kit_opt_follow(o, false);
    cs_kit_opt_bounds(o, lo, hi);
    double lrho = cs_kit_projection_length_scale(pr);
    cs_test_rng rng = {17};
    for (int64_t i = 0; i < nv; ++i) {
        q[i] *= 1 + cs_test_uniform(&rng, -0.005, 0.005);
        d[i] = cs_test_uniform(&rng, -1, 1) * (lo[i] < 0 ? 1 : lrho);
    }
    double J, F, P, an = 0;
    assert_int_equal(cs_kit_opt_stage1_eval(o, q, &J, &F, &P, gr, &err), CS_OK);
    cs_kit_preserve_eval e0, e1;
    assert_int_equal(des[0].family->evaluate(des[0].self, q, &e0, NULL, &err), CS_OK);
    assert_int_equal(des[1].family->evaluate(des[1].self, q + n0, &e1, NULL, &err), CS_OK);
    printf("    J %.9g = F %.9g (C-shell %.6g + grid %.6g) + P %.6g\n", J, F, e0.F, e1.F, P);
    assert_true(F == e0.F + e1.F && J == F + P);
    assert_true(P > 1e-4 * J);
    for (int64_t i = 0; i < nv; ++i) an += gr[i] * d[i];
    double fd = central(stage1_fn, o, q, d, nv, 1e-7);
    CS_CHECK_REL("stage 1 dJ/dq~ (C-shell and grid) vs central differences", fabs(an - fd) / fabs(fd), 3e-9);
    cs_kit_opt_follow(o, true);
    memcpy(q, cs_kit_rational_q0(r[0]), sizeof(double) * (size_t)n0);
    memcpy(q + n0, cs_kit_rational_q0(r[1]), sizeof(double) * (size_t)(nv - n0));
    double J0;
    assert_int_equal(cs_kit_opt_stage1_eval(o, q, &J0, NULL, NULL, NULL, &err), CS_OK);
    cs_opt_report rep;
    assert_true(cs_kit_opt_stage1(o, q, 4, &rep, &err) >= CS_OK);
    printf("    stage 1, %lld iterations: J %.6g -> %.6g (F %.6g, P %.4g)\n", (long long)rep.iterations, J0, row.J, row.F,
           row.P);
    assert_true(rep.iterations == 4 && row.iteration == 4 && row.J < 0.8 * J0);
    cs_kit_opt_destroy(&o);
    cs_kit_projection_destroy(&pr);
    cs_free(q), cs_free(el);
    cs_kit_ortho_destroy(&g);
    cs_ortho_file_destroy(&of);
    kit_design_free(&c);
}

/* Reuse (thesis Fig. 5.15) of a hand-made assignment: three designs using the linear and end parts
 * {L0, L1, E0}, {L1, L2} and {L0} (angular elements left out), whose Jaccard indices are 1/4, 1/3
 * and 0 by counting, their mean 7/36, and the index of all three 0; a part used twice within a
 * design counts once. */
static void kit_reuse_counts_the_shared_parts(void **state)
{
    (void)state;
    elem_set s = {0};
    /* design 0: L0 L1 L1 E0 A; design 1: L1 L2 A A; design 2: L0 A */
    const cs_kit_kind kinds[] = {CS_KIT_LINEAR, CS_KIT_LINEAR, CS_KIT_LINEAR, CS_KIT_END, CS_KIT_ANGULAR,
                                 CS_KIT_LINEAR, CS_KIT_LINEAR, CS_KIT_ANGULAR, CS_KIT_ANGULAR, CS_KIT_LINEAR, CS_KIT_ANGULAR};
    const int64_t assign[] = {0, 1, 1, 0, 0, 1, 2, 0, 0, 0, 0};
    int64_t nel = (int64_t)(sizeof kinds / sizeof kinds[0]);
    for (int64_t i = 0; i < nel; ++i) {
        cs_kit_kind k = kinds[i];
        s.el[s.n++] = (cs_kit_element){k, s.nv, 0, k == CS_KIT_ANGULAR ? -1 : 0, k == CS_KIT_ANGULAR ? 0 : -1};
        for (int a = 0; a < cs_kit_kind_size(k); ++a) s.q[s.nv++] = k == CS_KIT_ANGULAR ? 0.3 : 0.1 + 0.01 * (double)i;
    }
    cs_kit_projection *pr = make_projection(&s, 3, 1, 1, 1);
    cs_error err;
    double P;
    assert_int_equal(cs_kit_projection_solve(pr, s.q, &P, &err), CS_OK);
    assert_int_equal(cs_kit_projection_set_assignment(pr, s.q, assign, &err), CS_OK);
    const int64_t el0[] = {0, 5, 9}, n[] = {5, 4, 2};
    cs_kit_reuse r;
    assert_int_equal(cs_kit_reuse_compute(pr, s.el, s.n, 3, el0, n, &r, &err), CS_OK);
    const double want[9] = {1, 0.25, 1.0 / 3, 0.25, 1, 0, 1.0 / 3, 0, 1};
    assert_int_equal(r.ndesigns, 3);
    assert_int_equal(r.pieces, nel);
    for (int k = 0; k < 9; ++k) assert_true(r.pairwise[k] == want[k]);
    assert_true(fabs(r.mean - 7.0 / 36) <= 1e-16);
    assert_int_equal(r.nsubsets, 2);
    assert_true(fabs(r.subset_mean[0] - 7.0 / 36) <= 1e-16 && r.subset_mean[1] == 0);
    printf("    pairwise 1/4, 1/3, 0: mean %.17g (7/36 %+.3g), all three %g\n", r.mean, r.mean - 7.0 / 36,
           r.subset_mean[1]);
    cs_kit_reuse_free(&r);
    assert_null(r.pairwise);
    /* one design: its index with itself, no subsets; bad ranges are refused */
    assert_int_equal(cs_kit_reuse_compute(pr, s.el, s.n, 1, el0, n, &r, &err), CS_OK);
    assert_true(r.pairwise[0] == 1 && r.mean == 1 && r.nsubsets == 0 && r.pieces == 5);
    cs_kit_reuse_free(&r);
    const int64_t bad_n[] = {5, 4, 3};
    assert_int_equal(cs_kit_reuse_compute(pr, s.el, s.n, 3, el0, bad_n, &r, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "design 2"));
    assert_int_equal(cs_kit_reuse_compute(pr, s.el, s.n, 0, el0, n, &r, &err), CS_ERR_INVALID);
    cs_kit_projection_destroy(&pr);
}

int test_kit_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(kit_rational_straight_curves_give_the_straight_linkage),
        cmocka_unit_test(kit_rational_annulus_deploys_close_to_the_design),
        cmocka_unit_test(kit_rational_symmetric_rest_equilibrium_is_symmetric),
        cmocka_unit_test(kit_rational_rest_vjp_matches_finite_differences),
        cmocka_unit_test(kit_projection_updates_never_increase),
        cmocka_unit_test(kit_projection_mirrored_inputs_are_exact),
        cmocka_unit_test(kit_projection_parts_respect_element_bounds),
        cmocka_unit_test(kit_projection_gradient_matches_finite_differences),
        cmocka_unit_test(kit_projection_unsorted_part_values_are_sorted),
        cmocka_unit_test(kit_preserve_gradient_matches_finite_differences),
        cmocka_unit_test(kit_buckled_rest_state_is_followed_and_differentiated),
        cmocka_unit_test(kit_stage_gradients_match_finite_differences),
        cmocka_unit_test(kit_gradual_snap_reaches_the_parts_exactly),
        cmocka_unit_test(kit_stage1_rounds_raise_the_projection_weight),
        cmocka_unit_test(kit_threads_and_processes_give_the_serial_bits),
        cmocka_unit_test(kit_parallel_blocks_split_the_designs),
        cmocka_unit_test(kit_parallel_designs_share_numbers_and_failures),
        cmocka_unit_test(kit_processes_with_only_their_designs_give_the_serial_bits),
        cmocka_unit_test(kit_project_keeps_the_kit_parts),
        cmocka_unit_test(kit_project_onto_a_kit_of_another_design),
        cmocka_unit_test(kit_stages_mix_structure_families),
        cmocka_unit_test(kit_reuse_counts_the_shared_parts),
    };
    return cmocka_run_group_tests_name("kit", tests, NULL, NULL);
}
