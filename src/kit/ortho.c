/* Orthogonal gridshells (thesis §5.6 "Orthogonal Grids", Appendix B.4; cshell/kit_ortho.h design
 * note, docs/kit.md): uv-isolines of a surface patch as piecewise straight lamellas with one rigid
 * corner between neighbouring joints, rationalized by the shared core of src/kit/rational.c. */
#include "cshell/kit_ortho.h"
#include "kit_internal.h"

#include <math.h>
#include <string.h>

#include "cshell/target.h"
#include "cshell/trimesh.h"
#include "geom/vec3.h"

struct cs_kit_ortho {
    cs_kit_ortho_def def;
    const cs_surface *surf;
    cs_kit_rational *r;
    cs_linkage_def layout;
    cs_linkage_segment_def *segs;
    double *joints, *normals, *pts;
    int64_t fallbacks;
    double l0;
    cs_trimesh *mesh;
    cs_target *target;
    cs_joint_potential pot;
    int iterations;
    cs_newton *newton;
    /* preservation energy: the fit T, E0, w_T, the warm start (its q̃ and equilibrium), the last
     * evaluation's equilibrium, and scratch */
    cs_target *fit;
    double E0, w_target;
    cs_linkage_snapshot *warm, *last;
    double *q_warm, *q_last, *x, *gx, *lam, *gp, *tmp;
    bool follow;          /* every successful evaluation becomes the warm start */
    int64_t solves;       /* equilibrium solves so far, and their wall time (s) */
    double solve_seconds;
};

cs_kit_ortho_def cs_kit_ortho_def_default(void)
{
    cs_kit_ortho_def d;
    memset(&d, 0, sizeof d);
    d.nu = 5, d.nv = 5;
    d.edges_per_segment = 10;
    d.rational = cs_kit_rational_def_default();
    d.surface_weight = 1e-5;
    d.position_weight = 1e-7;
    d.mesh_refinement = 16;
    return d;
}

static cs_status check_def(const cs_kit_ortho_def *d, cs_error *err)
{
    if (d->nu < 2 || d->nv < 2 || d->nu > 4096 || d->nv > 4096)
        return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: nu, nv must be in 2..4096 (got %lld, %lld)",
                            (long long)d->nu, (long long)d->nv);
    if (d->edges_per_segment < 5 || d->edges_per_segment > 1000)
        return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: edges_per_segment must be in 5..1000 (got %lld)",
                            (long long)d->edges_per_segment);
    const cs_rod_edge_props *p = &d->props;
    double v[6] = {p->EA, p->B[0], p->B[1], p->B[2], p->GJ, p->rhoA};
    for (int k = 0; k < 6; ++k)
        if (!isfinite(v[k]))
            return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: props: a stiffness is not finite");
    if (!(p->EA > 0 && p->B[0] > 0 && p->B[2] > 0 && p->GJ > 0))
        return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: props: EA, B_uu, B_vv and GJ must be positive");
    if (!(fabs(p->B[1]) <= 1e-9 * p->B[2]) || p->B[2] < p->B[0])
        return cs_error_set(err, CS_ERR_INVALID,
                            "orthogonal grid: props: the section's strong axis must be along d2, the surface normal "
                            "(B_vv %.6g >= B_uu %.6g, B_uv %.3g = 0)",
                            p->B[2], p->B[0], p->B[1]);
    if (!(d->surface_weight >= 0 && isfinite(d->surface_weight)) ||
        !(d->position_weight >= 0 && isfinite(d->position_weight)) ||
        !(d->surface_weight + d->position_weight > 0))
        return cs_error_set(err, CS_ERR_INVALID,
                            "orthogonal grid: surface_weight and position_weight must be finite, >= 0, not both 0");
    if (d->mesh_refinement < 1 || d->mesh_refinement > 256 ||
        d->mesh_refinement * (d->nu > d->nv ? d->nu - 1 : d->nv - 1) > 4096)
        return cs_error_set(err, CS_ERR_INVALID,
                            "orthogonal grid: mesh_refinement %lld must be in 1..256 with at most 4096 cells a side",
                            (long long)d->mesh_refinement);
    return CS_OK;
}

/* x minus its component along unit t. */
static void reject(const double t[3], const double x[3], double o[3]) { v3_axpy(x, -v3_dot(t, x), t, o); }

/* The corner between joints a and b (unit normals na, nb, unit rod tangents ta, tb, mid-parameter
 * surface point m; design note): c = c0 + B y on the tangent planes' common line (or in the
 * common plane when they are parallel), minimizing Σ_k ‖Q_k (c − o_k)‖² + ε ‖c − m‖², Q_k the
 * projector normal to tangent line k. False when c is not ahead of both joints. */
static bool tangent_plane_corner(const double a[3], const double na[3], const double ta[3], const double b[3],
                                 const double nb[3], const double tb[3], const double m[3], double c[3])
{
    const double eps = 1e-8;
    double w[3], ab[3], c0[3], B[2][3];
    v3_cross(na, nb, w);
    v3_sub(b, a, ab);
    int nb_cols;
    if (v3_normalize(w) > 1e-4) {
        /* c0 = a + α na + β nb with na·(c0 − a) = 0, nb·(c0 − b) = 0 */
        double g = v3_dot(na, nb), delta = v3_dot(nb, ab), beta = delta / (1 - g * g), alpha = -g * beta;
        for (int i = 0; i < 3; ++i) c0[i] = a[i] + alpha * na[i] + beta * nb[i];
        v3_copy(w, B[0]);
        nb_cols = 1;
    } else {
        v3_copy(a, c0);
        v3_any_orthogonal(na, B[0]);
        v3_cross(na, B[0], B[1]);
        nb_cols = 2;
    }
    const double *o[2] = {a, b}, *t[2] = {ta, tb};
    double M[2][2] = {{0, 0}, {0, 0}}, rhs[2] = {0, 0}, QB[2][2][3], d[3], Qd[3];
    for (int k = 0; k < 2; ++k) {
        for (int p = 0; p < nb_cols; ++p) reject(t[k], B[p], QB[k][p]);
        v3_sub(o[k], c0, d);
        reject(t[k], d, Qd);
        for (int p = 0; p < nb_cols; ++p) {
            rhs[p] += v3_dot(QB[k][p], Qd);
            for (int q = 0; q < nb_cols; ++q) M[p][q] += v3_dot(QB[k][p], QB[k][q]);
        }
    }
    v3_sub(m, c0, d);
    for (int p = 0; p < nb_cols; ++p) {
        rhs[p] += eps * v3_dot(B[p], d);
        M[p][p] += eps;
    }
    double y[2] = {0, 0};
    if (nb_cols == 1) y[0] = rhs[0] / M[0][0];
    else {
        double det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
        y[0] = (M[1][1] * rhs[0] - M[0][1] * rhs[1]) / det, y[1] = (M[0][0] * rhs[1] - M[1][0] * rhs[0]) / det;
    }
    for (int i = 0; i < 3; ++i) c[i] = c0[i] + y[0] * B[0][i] + (nb_cols == 2 ? y[1] * B[1][i] : 0);
    double chord2 = v3_dot(ab, ab), ac[3], cb[3];
    v3_sub(c, a, ac), v3_sub(b, c, cb);
    return v3_dot(ac, ab) > 0.05 * chord2 && v3_dot(cb, ab) > 0.05 * chord2 && v3_dot(ac, ac) < 4 * chord2 &&
           v3_dot(cb, cb) < 4 * chord2;
}

/* Unit d1 = d2 × t of a piece with tangent t at a joint of normal n. */
static void piece_d1(const double n[3], const double t[3], double d1[3])
{
    v3_cross(n, t, d1);
    v3_normalize(d1);
}

/* The corner's turn in the lamella's plane (design note): 2 tan(θ/2) = −½ κb · (d1_in + d1_out). */
static double corner_angle(const double a[3], const double na[3], const double c[3], const double b[3],
                           const double nb[3])
{
    double u[3], v[3], kb[3], d1a[3], d1b[3];
    v3_sub(c, a, u), v3_sub(b, c, v);
    v3_normalize(u), v3_normalize(v);
    v3_cross(u, v, kb);
    v3_scale(kb, 2 / (1 + v3_dot(u, v)), kb);
    piece_d1(na, u, d1a), piece_d1(nb, v, d1b);
    double k2 = -0.5 * (v3_dot(kb, d1a) + v3_dot(kb, d1b));
    return 2 * atan(0.5 * k2);
}

/* Joints on S with their normals and each direction's unit tangent (tan: 6 per joint, S_u then S_v). */
static cs_status place_joints(cs_kit_ortho *o, double *tan, cs_error *err)
{
    int64_t nu = o->def.nu, nv = o->def.nv;
    for (int64_t k = 0; k < nv; ++k)
        for (int64_t i = 0; i < nu; ++i) {
            int64_t j = k * nu + i;
            double u = (double)i / (double)(nu - 1), v = (double)k / (double)(nv - 1);
            cs_surface_point sp;
            cs_surface_eval(o->surf, u, v, &sp);
            v3_copy(sp.S, o->joints + 3 * j);
            v3_copy(sp.Su, tan + 6 * j), v3_copy(sp.Sv, tan + 6 * j + 3);
            bool ok = cs_surface_normal(o->surf, u, v, o->normals + 3 * j);
            ok = ok && v3_normalize(tan + 6 * j) > 0 && v3_normalize(tan + 6 * j + 3) > 0;
            if (!ok)
                return cs_error_set(err, CS_ERR_INVALID,
                                    "orthogonal grid: joint %lld at (u, v) = (%.6g, %.6g): the surface is singular there",
                                    (long long)j, u, v);
        }
    return CS_OK;
}

/* The rods' segments in rod order: rods of constant v_k (along S_u) first, then of constant u_i. */
static void build_segments(cs_kit_ortho *o)
{
    int64_t nu = o->def.nu, nv = o->def.nv, s = 0;
    for (int dir = 0; dir < 2; ++dir) {
        int64_t nrods = dir == 0 ? nv : nu, nalong = dir == 0 ? nu : nv;
        for (int64_t r = 0; r < nrods; ++r)
            for (int64_t i = 0; i + 1 < nalong; ++i, ++s) {
                cs_linkage_segment_def *sd = &o->segs[s];
                *sd = cs_linkage_segment_def_default();
                sd->joint_start = dir == 0 ? r * nu + i : i * nu + r;
                sd->joint_end = dir == 0 ? r * nu + i + 1 : (i + 1) * nu + r;
                sd->rod = dir == 0 ? r : nv + r;
                sd->props = o->def.props;
                sd->npoints = 3;
                sd->points = o->pts + 9 * s;
            }
    }
}

/* Corners, q0 and the pieces' polylines (design note). */
static void place_corners(cs_kit_ortho *o, const double *tan)
{
    cs_kit_rational *r = o->r;
    int64_t nu = o->def.nu;
    for (int64_t s = 0; s < o->layout.nsegments; ++s) {
        const cs_linkage_segment_def *sd = &o->segs[s];
        int64_t ja = sd->joint_start, jb = sd->joint_end;
        int dir = sd->rod < o->def.nv ? 0 : 1; /* 0: along S_u */
        const double *a = o->joints + 3 * ja, *b = o->joints + 3 * jb;
        double ua = (double)(ja % nu) / (double)(nu - 1), va = (double)(ja / nu) / (double)(o->def.nv - 1);
        double ub = (double)(jb % nu) / (double)(nu - 1), vb = (double)(jb / nu) / (double)(o->def.nv - 1);
        double m[3], c[3];
        cs_surface_position(o->surf, 0.5 * (ua + ub), 0.5 * (va + vb), m);
        if (!tangent_plane_corner(a, o->normals + 3 * ja, tan + 6 * ja + 3 * dir, b, o->normals + 3 * jb,
                                  tan + 6 * jb + 3 * dir, m, c))
            v3_copy(m, c), o->fallbacks++;
        double *P = o->pts + 9 * s, ac[3], cb[3];
        v3_copy(a, P), v3_copy(c, P + 3), v3_copy(b, P + 6);
        v3_sub(c, a, ac), v3_sub(b, c, cb);
        csi_kit_seg *g = &r->seg[s];
        double L1 = v3_norm(ac), L2 = v3_norm(cb);
        r->q0[g->var_in] = L1, r->q0[g->var_out] = L2;
        r->q0[g->var_angle] = corner_angle(a, o->normals + 3 * ja, c, b, o->normals + 3 * jb);
        v3_copy(c, g->corner);
        csi_kit_rational_split(r, s, L1, L2);
    }
}

/* The attraction of the joints to S and to the layout's joints (design note). */
static cs_status set_attraction(cs_kit_ortho *o, cs_error *err)
{
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    int64_t nj = o->layout.njoints, k = o->def.mesh_refinement;
    double yv0 = cs_linkage_stiffness_volume(lk);
    o->l0 = cs_target_length_scale(o->joints, nj);
    if (!(o->l0 > 0)) return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: the joints have no extent");
    o->mesh = cs_surface_mesh(o->surf, k * (o->def.nu - 1), k * (o->def.nv - 1), err);
    if (!o->mesh) return err ? err->status : CS_ERR_INVALID;
    if (o->def.surface_weight > 0) {
        cs_target_def td = cs_target_def_default();
        td.weight = o->def.surface_weight * yv0 * (double)nj; /* per joint ½ w Y V0 / l0² d² */
        td.length_scale = o->l0, td.mesh = o->mesh, td.njoints = nj;
        o->target = cs_target_create(&td, err);
        if (!o->target) return err ? err->status : CS_ERR_INVALID;
        o->pot = cs_target_joint_potential(o->target);
        cs_status st = cs_linkage_set_joint_potential(lk, &o->pot, err);
        if (st != CS_OK) return st;
    }
    return o->def.position_weight > 0 ? cs_linkage_set_attraction(lk, o->def.position_weight, o->joints, err) : CS_OK;
}

cs_kit_ortho *cs_kit_ortho_create(const cs_surface *s, const cs_kit_ortho_def *def, cs_error *err)
{
    CS_ASSERT(s && def);
    if (check_def(def, err) != CS_OK) return NULL;
    cs_kit_ortho *o = cs_calloc(1, sizeof *o);
    if (!o) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory laying out an orthogonal grid");
        return NULL;
    }
    o->def = *def, o->surf = s;
    int64_t nj = def->nu * def->nv, ns = def->nv * (def->nu - 1) + def->nu * (def->nv - 1);
    o->joints = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    o->normals = cs_malloc(sizeof(double) * 3 * (size_t)nj);
    o->pts = cs_malloc(sizeof(double) * 9 * (size_t)ns);
    o->segs = cs_malloc(sizeof *o->segs * (size_t)ns);
    double *tan = cs_malloc(sizeof(double) * 6 * (size_t)nj);
    cs_linkage_segment_def *work = cs_malloc(sizeof *work * (size_t)ns);
    cs_status st = CS_OK;
    if (!o->joints || !o->normals || !o->pts || !o->segs || !tan || !work)
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory laying out an orthogonal grid");
    if (st == CS_OK) st = place_joints(o, tan, err);
    if (st == CS_OK) {
        build_segments(o);
        cs_linkage_def *L = &o->layout;
        *L = cs_linkage_def_default();
        L->njoints = nj, L->joint_positions = o->joints, L->joint_normals = o->normals;
        L->nsegments = ns, L->segments = o->segs, L->edges_per_segment = def->edges_per_segment;
        o->r = csi_kit_rational_alloc(L, &def->rational, 1, 3, err);
        if (!o->r) st = err ? err->status : CS_ERR_INVALID;
    }
    if (st == CS_OK) {
        place_corners(o, tan);
        cs_linkage_def lay = o->layout;
        memcpy(work, o->segs, sizeof *work * (size_t)ns);
        st = csi_kit_rational_finish(o->r, &o->layout, &lay, work, err);
    }
    if (st == CS_OK) st = set_attraction(o, err);
    if (st == CS_OK) {
        cs_linkage *lk = cs_kit_rational_linkage(o->r);
        cs_newton_def nd = csi_kit_rational_newton_def(o->r);
        cs_model m = cs_linkage_model(lk);
        if (!(o->newton = cs_newton_create(&m, cs_linkage_fixed(lk), &nd, err))) st = err ? err->status : CS_ERR_NOMEM;
    }
    cs_free(tan), cs_free(work);
    if (st != CS_OK) cs_kit_ortho_destroy(&o);
    return o;
}

void cs_kit_ortho_destroy(cs_kit_ortho **o)
{
    if (!o || !*o) return;
    cs_kit_rational_destroy(&(*o)->r);
    cs_target_destroy(&(*o)->target), cs_target_destroy(&(*o)->fit);
    cs_newton_destroy(&(*o)->newton);
    cs_linkage_snapshot_destroy(&(*o)->warm), cs_linkage_snapshot_destroy(&(*o)->last);
    cs_free((*o)->q_warm);
    cs_trimesh_destroy(&(*o)->mesh);
    cs_free((*o)->joints), cs_free((*o)->normals), cs_free((*o)->pts), cs_free((*o)->segs);
    cs_free(*o);
    *o = NULL;
}

cs_kit_rational *cs_kit_ortho_rational(cs_kit_ortho *o) { return o->r; }
const cs_linkage_def *cs_kit_ortho_layout(const cs_kit_ortho *o) { return &o->layout; }
int64_t cs_kit_ortho_fallbacks(const cs_kit_ortho *o) { return o->fallbacks; }

cs_status cs_kit_ortho_measure(cs_kit_ortho *o, cs_kit_ortho_eval *ev, cs_error *err)
{
    CS_ASSERT(o && ev);
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    int64_t n = cs_linkage_nvars(lk), nj = cs_linkage_njoints(lk), ns = cs_linkage_nsegments(lk);
    const double *q = cs_linkage_state(lk);
    double *g = cs_malloc(sizeof(double) * (size_t)(n + 4 * nj));
    if (!g) return cs_error_set(err, CS_ERR_NOMEM, "out of memory measuring an orthogonal grid");
    double *x = g + n, *dev = x + 3 * nj;
    memset(ev, 0, sizeof *ev);
    cs_rod_energy_terms t;
    double total = cs_linkage_energy(lk, q, &t);
    ev->energy = t.stretch + t.bend + t.twist;
    ev->energy_rel = ev->energy / cs_linkage_stiffness_volume(lk);
    ev->attraction = total - ev->energy;
    ev->length = o->l0;
    cs_status st = cs_linkage_gradient(lk, q, g, err);
    if (st == CS_OK) {
        double s2 = 0;
        for (int64_t i = 0; i < n; ++i) s2 += g[i] * g[i];
        ev->residual = sqrt(s2);
        for (int64_t j = 0; j < nj; ++j) memcpy(x + 3 * j, q + cs_linkage_joint_var(lk, j), sizeof(double) * 3);
        s2 = 0;
        for (int64_t j = 0; j < nj && st == CS_OK; ++j) {
            cs_trimesh_hit hit;
            st = cs_trimesh_closest(o->mesh, x + 3 * j, &hit, err);
            dev[j] = sqrt(hit.sqdist) / o->l0;
            ev->max_deviation = fmax(ev->max_deviation, dev[j]), s2 += dev[j] * dev[j];
        }
        ev->rms_deviation = sqrt(s2 / (double)nj);
        ev->max_vertex_deviation = ev->max_deviation;
        for (int64_t s = 0; s < ns && st == CS_OK; ++s) {
            const double *xs = cs_linkage_segment_state(lk, s);
            for (int64_t k = 1; k < o->def.edges_per_segment && st == CS_OK; ++k) {
                cs_trimesh_hit hit;
                st = cs_trimesh_closest(o->mesh, xs + 3 * k, &hit, err);
                ev->max_vertex_deviation = fmax(ev->max_vertex_deviation, sqrt(hit.sqdist) / o->l0);
            }
        }
    }
    cs_free(g);
    return st;
}

/* Newton from the linkage's state; the linkage is left at the solution. A solve that does not
 * converge or ends unstable is CS_NOT_CONVERGED. */
static cs_status equilibrium(cs_kit_ortho *o, cs_newton_report *rep, cs_error *err)
{
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    int64_t n = cs_linkage_nvars(lk);
    double *x = cs_malloc(sizeof(double) * (size_t)n);
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "out of memory solving an orthogonal grid");
    memcpy(x, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    memset(rep, 0, sizeof *rep);
    cs_status st = cs_newton_solve(o->newton, x, rep, err);
    o->iterations = rep->iterations;
    o->solves++, o->solve_seconds += rep->seconds_total;
    if (st >= CS_OK) {
        cs_status s2 = cs_linkage_set_state(lk, x, err);
        if (s2 != CS_OK) st = s2;
    }
    cs_free(x);
    if (st == CS_OK && !rep->stable)
        st = cs_error_set(err, CS_NOT_CONVERGED, "orthogonal grid: the equilibrium is unstable");
    else if (st > CS_OK)
        st = cs_error_set(err, st, "orthogonal grid: the equilibrium %s after %d iterations", cs_status_name(st),
                          rep->iterations);
    return st;
}

cs_status cs_kit_ortho_solve(cs_kit_ortho *o, cs_newton_report *rep, cs_kit_ortho_eval *ev, cs_error *err)
{
    CS_ASSERT(o);
    cs_newton_report local;
    cs_status st = equilibrium(o, rep ? rep : &local, err);
    if (st == CS_OK && ev) {
        st = cs_kit_ortho_measure(o, ev, err);
        ev->iterations = o->iterations;
    }
    return st;
}

cs_kit_ortho_preserve_def cs_kit_ortho_preserve_def_default(void)
{
    cs_kit_ortho_preserve_def d;
    d.w_target = 1e4;
    return d;
}

cs_status cs_kit_ortho_preserve_start(cs_kit_ortho *o, const cs_kit_ortho_preserve_def *def, cs_error *err)
{
    CS_ASSERT(o && def);
    if (!(def->w_target >= 0) || !isfinite(def->w_target))
        return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: preservation energy: w_target must be >= 0");
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk), nv = cs_kit_rational_nvars(o->r);
    int64_t nj = o->layout.njoints;
    if (!o->q_warm) {
        o->q_warm = cs_malloc(sizeof(double) * (size_t)(2 * nv + 3 * n + np + (n > np ? n : np)));
        if (!o->q_warm) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        o->q_last = o->q_warm + nv, o->x = o->q_last + nv, o->gx = o->x + n, o->lam = o->gx + n;
        o->gp = o->lam + n, o->tmp = o->gp + np;
        cs_target_def td = cs_target_def_default();
        td.length_scale = o->l0, td.mesh = o->mesh, td.njoints = nj;
        if (!(o->fit = cs_target_create(&td, err))) return err ? err->status : CS_ERR_INVALID;
        if (!(o->warm = cs_linkage_snapshot_create(lk, err)) || !(o->last = cs_linkage_snapshot_create(lk, err)))
            return err ? err->status : CS_ERR_NOMEM;
    }
    o->w_target = def->w_target;
    memcpy(o->q_warm, cs_kit_rational_q0(o->r), sizeof(double) * (size_t)nv);
    cs_status st = cs_kit_rational_set(o->r, o->q_warm, err);
    cs_newton_report rep;
    if (st == CS_OK) st = equilibrium(o, &rep, err);
    if (st != CS_OK) return st;
    o->E0 = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    if (!(o->E0 > 0) || !isfinite(o->E0))
        return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: the start equilibrium has no energy (%g J) to scale by",
                            o->E0);
    cs_linkage_snapshot_save(o->warm, lk);
    cs_linkage_snapshot_save(o->last, lk);
    memcpy(o->q_last, o->q_warm, sizeof(double) * (size_t)nv);
    return CS_OK;
}

/* The fit T at the linkage's state (1/(2 n_j l0²)) Σ_j d(x_j, S)², its gradient into the joints'
 * positions of gx (overwritten elsewhere: added) with weight w when gx is not NULL. */
static cs_status fit_term(cs_kit_ortho *o, double *gx, double w, double *T, cs_error *err)
{
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    int64_t nj = o->layout.njoints;
    const double *q = cs_linkage_state(lk);
    double *xj = o->tmp, *gj = o->lam;
    for (int64_t j = 0; j < nj; ++j) memcpy(xj + 3 * j, q + cs_linkage_joint_var(lk, j), sizeof(double) * 3);
    cs_status st = cs_target_eval(o->fit, xj, T, gx ? gj : NULL, NULL, err);
    if (st == CS_OK && gx)
        for (int64_t j = 0; j < nj; ++j)
            for (int c = 0; c < 3; ++c) gx[cs_linkage_joint_var(lk, j) + CS_LINKAGE_P + c] += w * gj[3 * j + c];
    return st;
}

cs_status cs_kit_ortho_preserve(cs_kit_ortho *o, const double *qt, cs_kit_ortho_preserve_eval *ev, double *grad,
                                cs_error *err)
{
    CS_ASSERT(o && qt);
    if (!o->warm) return cs_error_set(err, CS_ERR_INVALID, "orthogonal grid: preservation energy before its start");
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk), nv = cs_kit_rational_nvars(o->r);
    cs_kit_ortho_preserve_eval e;
    memset(&e, 0, sizeof e);
    cs_status st = cs_kit_rational_set(o->r, qt, err);
    if (st != CS_OK) return st;
    cs_linkage_snapshot_restore(o->warm, lk);
    cs_newton_report rep;
    st = equilibrium(o, &rep, err);
    e.newton_iterations = rep.iterations;
    if (st != CS_OK) return st;
    const double *x = cs_linkage_state(lk);
    double E = cs_linkage_energy(lk, x, NULL), T = 0;
    if (grad) {
        /* ∂F/∂x = ∇E / E0 (the solve's residual) + w_T ∇T; H λ = ∂F/∂x; dF/dp = ∂E/∂p / E0 − λᵀ ∂²E/∂x∂p */
        if ((st = cs_linkage_gradient(lk, x, o->gx, err)) != CS_OK) return st;
        for (int64_t i = 0; i < n; ++i) o->gx[i] /= o->E0;
    }
    if ((st = fit_term(o, grad ? o->gx : NULL, o->w_target, &T, err)) != CS_OK) return st;
    if (grad) {
        if ((st = cs_linkage_param_gradient(lk, x, o->gp, err)) != CS_OK) return st;
        for (int64_t i = 0; i < np; ++i) o->gp[i] /= o->E0;
        if ((st = cs_newton_solve_last(o->newton, o->gx, o->lam, err)) != CS_OK) return st;
        if ((st = cs_linkage_mixed_vjp(lk, x, o->lam, o->tmp, err)) != CS_OK) return st;
        for (int64_t i = 0; i < np; ++i) o->gp[i] -= o->tmp[i];
        cs_kit_rational_rest_vjp(o->r, qt, o->gp, grad);
    }
    e.energy = E, e.energy_term = E / o->E0, e.target_term = o->w_target * T, e.F = e.energy_term + e.target_term;
    e.deviation = sqrt(2 * T);
    cs_linkage_snapshot_save(o->last, lk);
    memcpy(o->q_last, qt, sizeof(double) * (size_t)nv);
    if (o->follow) cs_kit_ortho_preserve_accept(o);
    if (ev) *ev = e;
    return CS_OK;
}

void cs_kit_ortho_preserve_accept(cs_kit_ortho *o)
{
    CS_ASSERT(o && o->warm);
    cs_linkage *lk = cs_kit_rational_linkage(o->r);
    cs_linkage_snapshot_restore(o->last, lk);
    cs_linkage_snapshot_save(o->warm, lk);
    memcpy(o->q_warm, o->q_last, sizeof(double) * (size_t)cs_kit_rational_nvars(o->r));
}

double cs_kit_ortho_preserve_energy0(const cs_kit_ortho *o) { return o->E0; }

void cs_kit_ortho_preserve_follow(cs_kit_ortho *o, bool follow) { o->follow = follow; }

/* ---------------------------------------------------------------------------------- */
/* Orthogonal grids as a structure family of the stages (cshell/kit.h design note "structure
 * families"): F of one equilibrium, the warm start its q̃ and state. */

static cs_kit_rational *grid_rational(void *self) { return ((cs_kit_ortho *)self)->r; }

static cs_status grid_evaluate(void *self, const double *qt, cs_kit_preserve_eval *ev, double *grad, cs_error *err)
{
    cs_kit_ortho_preserve_eval e;
    cs_status st = cs_kit_ortho_preserve(self, qt, &e, grad, err);
    if (st == CS_OK && ev)
        *ev = (cs_kit_preserve_eval){.F = e.F, .energy_term = e.energy_term, .target_term = e.target_term,
                                     .rest_energy = e.energy, .energy = e.energy, .deviation = e.deviation,
                                     .newton_iterations = e.newton_iterations};
    return st;
}

static void grid_accept(void *self) { cs_kit_ortho_preserve_accept(self); }
static bool grid_following(const void *self) { return ((const cs_kit_ortho *)self)->follow; }
static void grid_follow(void *self, bool on) { cs_kit_ortho_preserve_follow(self, on); }
static const double *grid_warm_q(const void *self) { return ((const cs_kit_ortho *)self)->q_warm; }

/* The warm start as numbers: q̃, then its snapshot. */
static int64_t grid_warm_size(const void *self)
{
    const cs_kit_ortho *o = self;
    int64_t a;
    cs_linkage_snapshot_data(o->warm, &a);
    return cs_kit_rational_nvars(o->r) + a;
}

static void grid_warm_get(const void *self, double *values)
{
    const cs_kit_ortho *o = self;
    int64_t a, nv = cs_kit_rational_nvars(o->r);
    const double *w = cs_linkage_snapshot_data(o->warm, &a);
    memcpy(values, o->q_warm, sizeof(double) * (size_t)nv);
    memcpy(values + nv, w, sizeof(double) * (size_t)a);
}

static cs_status grid_warm_set(void *self, const double *v, cs_error *err)
{
    cs_kit_ortho *o = self;
    int64_t a, nv = cs_kit_rational_nvars(o->r);
    cs_linkage_snapshot_data(o->warm, &a);
    memcpy(o->q_warm, v, sizeof(double) * (size_t)nv);
    memcpy(o->q_last, v, sizeof(double) * (size_t)nv);
    cs_status st = cs_linkage_snapshot_set_data(o->warm, v + nv, a, err);
    return st == CS_OK ? cs_linkage_snapshot_set_data(o->last, v + nv, a, err) : st;
}

static cs_status grid_restore(void *self, cs_error *err)
{
    cs_kit_ortho *o = self;
    cs_status st = cs_kit_rational_set(o->r, o->q_warm, err);
    if (st == CS_OK) cs_linkage_snapshot_restore(o->warm, cs_kit_rational_linkage(o->r));
    return st;
}

static void grid_solve_stats(const void *self, int64_t *solves, double *seconds)
{
    const cs_kit_ortho *o = self;
    if (solves) *solves = o->solves;
    if (seconds) *seconds = o->solve_seconds;
}

static const cs_kit_family grid_family = {
    .name = "orthogonal grid",   .rational = grid_rational, .evaluate = grid_evaluate, .accept = grid_accept,
    .following = grid_following, .follow = grid_follow,     .warm_q = grid_warm_q,     .warm_size = grid_warm_size,
    .warm_get = grid_warm_get,   .warm_set = grid_warm_set, .restore = grid_restore,   .solve_stats = grid_solve_stats,
};

cs_kit_design cs_kit_ortho_design(cs_kit_ortho *o)
{
    CS_ASSERT(o && o->warm);
    return (cs_kit_design){&grid_family, o};
}
