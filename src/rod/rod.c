/* Discrete elastic rod: state, reference frames, energy, gradient, Hessian and the
 * mixed derivative with respect to rest quantities (see include/cshell/rod.h).
 *
 * Everything is computed per stencil: one edge for stretching, one interior vertex
 * (its two edges and two angles) for bending and twisting. Stencil quantities are
 * derived in the local variables y = (e0, e1, θ0, θ1) (the two edge vectors and
 * angles), then mapped to vertex variables with e0 = x_i - x_{i-1}, e1 = x_{i+1} - x_i.
 * Nothing is cached between calls, so const functions are reentrant. */
#include "cshell/rod.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geom/vec3.h"
#include "rod/rod_internal.h"

/* ---------------------------------------------------------------------------------- */
/* Parameter layout helpers */

int64_t cs_rod_nparams(const cs_rod *rod) { return 2 * rod->ne + 3 * rod->ni; }
static double *rest_len(const cs_rod *r) { return r->p; }
static double *rest_kappa(const cs_rod *r) { return r->p + r->ne; }
static double *rest_twist(const cs_rod *r) { return r->p + r->ne + 2 * r->ni; }
static double *section_scale(const cs_rod *r) { return r->p + r->ne + 3 * r->ni; }
static int64_t param_kappa(const cs_rod *r, int64_t i) { return r->ne + 2 * (i - 1); }
static int64_t param_twist(const cs_rod *r, int64_t i) { return r->ne + 2 * r->ni + (i - 1); }
static int64_t param_scale(const cs_rod *r, int64_t j) { return r->ne + 3 * r->ni + j; }

/* The two edges of stencil i (i − 1 and i, the closing stencil of a ring: nv − 1 and 0). */
static void stencil_edges(const cs_rod *r, int64_t i, int64_t e[2])
{
    e[0] = i - 1, e[1] = csi_rod_stencil_edge(r, i);
}

/* Rod variable indices of the positions of edge j's two vertices (tail, then head). */
static void edge_indices(const cs_rod *r, int64_t j, int64_t idx[6])
{
    int64_t h = csi_rod_edge_head(r, j);
    for (int a = 0; a < 3; ++a) idx[a] = 3 * j + a, idx[3 + a] = 3 * h + a;
}

/* Edge vector of edge j at x. */
static void edge_vector(const cs_rod *r, const double *x, int64_t j, double e[3])
{
    v3_sub(x + 3 * csi_rod_edge_head(r, j), x + 3 * j, e);
}

cs_rod_edge_props cs_rod_edge_props_from_section(const cs_section_props *sp, double E, double G, double density)
{
    CS_ASSERT(sp);
    cs_rod_edge_props e;
    e.EA = E * sp->area;
    e.B[0] = E * sp->I_uu;
    e.B[1] = E * sp->I_uv;
    e.B[2] = E * sp->I_vv;
    e.GJ = G * sp->J;
    e.rhoA = density * sp->area;
    return e;
}

cs_rod_def cs_rod_def_default(void)
{
    cs_rod_def d;
    memset(&d, 0, sizeof d);
    return d;
}

void cs_rod_set_terms(cs_rod *rod, unsigned terms) { rod->terms = terms & CS_ROD_ALL; }

int64_t cs_rod_nvertices(const cs_rod *rod) { return rod->nv; }
int64_t cs_rod_nedges(const cs_rod *rod) { return rod->ne; }
bool cs_rod_closed(const cs_rod *rod) { return rod->closed; }
int64_t cs_rod_nstencils(const cs_rod *rod) { return rod->ni; }
int64_t cs_rod_nvars(const cs_rod *rod) { return 3 * rod->nv + rod->ne; }
int64_t cs_rod_theta_index(const cs_rod *rod, int64_t edge) { return 3 * rod->nv + edge; }
const cs_rod_edge_props *cs_rod_edge(const cs_rod *rod, int64_t edge)
{
    CS_ASSERT(rod && edge >= 0 && edge < rod->ne);
    return &rod->props[edge];
}
const double *cs_rod_rest_lengths(const cs_rod *rod) { return rest_len(rod); }
const double *cs_rod_rest_curvatures(const cs_rod *rod) { return rest_kappa(rod); }
const double *cs_rod_rest_twists(const cs_rod *rod) { return rest_twist(rod); }
const double *cs_rod_section_scales(const cs_rod *rod) { return section_scale(rod); }

/* Lumped masses (the same per-vertex lumping as the gravity load of rod problems): half of every edge's
 * mass on each of its vertices; θ gets the edge's polar inertia (header note). */
double csi_rod_vertex_mass(const cs_rod *r, int64_t v, bool unit_density)
{
    const double *lb = rest_len(r), *s = section_scale(r);
    double m = 0;
    int64_t prev = v > 0 ? v - 1 : (r->closed ? r->ne - 1 : -1); /* a ring's vertex 0 ends edge nv − 1 */
    if (prev >= 0) m += 0.5 * (unit_density ? 1.0 : r->props[prev].rhoA) * s[prev] * s[prev] * lb[prev];
    if (v < r->ne) m += 0.5 * (unit_density ? 1.0 : r->props[v].rhoA) * s[v] * s[v] * lb[v];
    return m;
}

void cs_rod_lumped_mass(const cs_rod *rod, bool unit_density, double *m)
{
    for (int64_t v = 0; v < rod->nv; ++v) m[3 * v] = m[3 * v + 1] = m[3 * v + 2] = csi_rod_vertex_mass(rod, v, unit_density);
    const double *lb = rest_len(rod), *s = section_scale(rod);
    for (int64_t j = 0; j < rod->ne; ++j) {
        const cs_rod_edge_props *p = &rod->props[j];
        double s2 = s[j] * s[j], rhoA = unit_density ? 1.0 : p->rhoA;
        m[3 * rod->nv + j] = rhoA * s2 * (p->B[0] + p->B[2]) * s2 / p->EA * lb[j];
    }
}

void cs_rod_rest_state(const cs_rod *rod, double *x)
{
    memcpy(x, rod->rest_points, sizeof(double) * 3 * (size_t)rod->nv);
    memset(x + 3 * rod->nv, 0, sizeof(double) * (size_t)rod->ne);
}

/* ---------------------------------------------------------------------------------- */
/* Frames */

/* Edge vector, tangent, length, reference director (time-parallel transport of the
 * stored source, Bergou 2010 §4) and material directors of edge j at x.
 * Returns false for a zero-length edge or a tangent that flipped against its source. */
bool csi_rod_edge_frame(const cs_rod *r, const double *x, int64_t j, csi_rod_frame *f)
{
    edge_vector(r, x, j, f->e);
    f->l = v3_norm(f->e);
    if (!(f->l > 0) || !isfinite(f->l)) return false;
    v3_scale(f->e, 1.0 / f->l, f->t);
    const double *ts = r->src_t + 3 * j;
    if (v3_dot(ts, f->t) <= -1.0 + 1e-12) return false;
    v3_transport(ts, f->t, r->src_a + 3 * j, f->a);
    /* Re-orthonormalize against round-off drift. */
    v3_axpy(f->a, -v3_dot(f->a, f->t), f->t, f->a);
    v3_normalize(f->a);
    v3_cross(f->t, f->a, f->b);
    double th = x[3 * r->nv + j], c = cos(th), s = sin(th);
    for (int k = 0; k < 3; ++k) {
        f->d1[k] = c * f->a[k] + s * f->b[k];
        f->d2[k] = -s * f->a[k] + c * f->b[k];
    }
    return true;
}

/* Reference twist at interior vertex i: signed angle from P(t0→t1) a0 to a1 about t1,
 * unwrapped to the 2π-branch nearest to the stored value so it stays continuous. */
static double reference_twist(const csi_rod_frame *f0, const csi_rod_frame *f1, double near)
{
    double u[3];
    v3_transport(f0->t, f1->t, f0->a, u);
    double m = v3_signed_angle(u, f1->a, f1->t);
    return m + 2 * CS_PI * round((near - m) / (2 * CS_PI));
}

/* Geometry of interior vertex i from its two edge frames: curvature binormal
 * κb = 2 t0×t1 / (1 + t0·t1), material curvature κ and twist m (docs/equations.md "Strains"). */
static bool stencil_from_frames(const cs_rod *r, const double *x, int64_t i, csi_rod_stencil *s)
{
    double chi = 1.0 + v3_dot(s->f[0].t, s->f[1].t);
    if (!(chi > 1e-12)) return false; /* edge folded back onto itself */
    v3_cross(s->f[0].t, s->f[1].t, s->kb);
    v3_scale(s->kb, 2.0 / chi, s->kb);
    s->kappa[0] = 0.5 * (v3_dot(s->kb, s->f[0].d2) + v3_dot(s->kb, s->f[1].d2));
    s->kappa[1] = -0.5 * (v3_dot(s->kb, s->f[0].d1) + v3_dot(s->kb, s->f[1].d1));
    s->mref = reference_twist(&s->f[0], &s->f[1], r->ref_twist[i - 1]);
    s->m = x[3 * r->nv + csi_rod_stencil_edge(r, i)] - x[3 * r->nv + i - 1] + s->mref;
    return true;
}

bool csi_rod_stencil_at(const cs_rod *r, const double *x, int64_t i, csi_rod_stencil *s)
{
    if (!csi_rod_edge_frame(r, x, i - 1, &s->f[0]) || !csi_rod_edge_frame(r, x, csi_rod_stencil_edge(r, i), &s->f[1]))
        return false;
    return stencil_from_frames(r, x, i, s);
}

/* Stencils visited in order share edge frames: each frame is computed once. */
typedef struct stencil_walk {
    csi_rod_frame prev;
    bool prev_ok;
} stencil_walk;

static void walk_start(const cs_rod *r, const double *x, stencil_walk *w)
{
    memset(&w->prev, 0, sizeof w->prev); /* copied by the first walk_next even without an edge */
    w->prev_ok = r->ne > 0 && csi_rod_edge_frame(r, x, 0, &w->prev);
}

/* Stencil of vertex i (called for i = 1, 2, ... in order); false on degenerate geometry. */
static bool walk_next(const cs_rod *r, const double *x, int64_t i, stencil_walk *w, csi_rod_stencil *s)
{
    s->f[0] = w->prev;
    bool ok0 = w->prev_ok;
    w->prev_ok = csi_rod_edge_frame(r, x, csi_rod_stencil_edge(r, i), &s->f[1]);
    w->prev = s->f[1];
    return ok0 && w->prev_ok && stencil_from_frames(r, x, i, s);
}

void cs_rod_material_frame(const cs_rod *rod, const double *x, int64_t edge, double t[3],
                           double d1[3], double d2[3])
{
    CS_ASSERT(rod && x && edge >= 0 && edge < rod->ne);
    csi_rod_frame f;
    if (!csi_rod_edge_frame(rod, x, edge, &f)) {
        v3_set(t, NAN, NAN, NAN), v3_copy(t, d1), v3_copy(t, d2);
        return;
    }
    v3_copy(f.t, t), v3_copy(f.d1, d1), v3_copy(f.d2, d2);
}

void cs_rod_vertex_strain(const cs_rod *rod, const double *x, int64_t vertex, double kappa[2],
                          double *twist)
{
    CS_ASSERT(rod && x && vertex >= 0 && vertex < rod->nv);
    int64_t i = csi_rod_vertex_stencil(rod, vertex);
    CS_ASSERT(i > 0);
    csi_rod_stencil s;
    if (!csi_rod_stencil_at(rod, x, i, &s)) {
        kappa[0] = kappa[1] = *twist = NAN;
        return;
    }
    kappa[0] = s.kappa[0], kappa[1] = s.kappa[1], *twist = s.m;
}

/* Transport the sources to the tangents of x (time-parallel, Bergou 2010) and refresh
 * the continuous reference twist. With from_rest, transport from the rest frames instead
 * (space-parallel from rest to deformed, Bergou 2008) and unwrap near the rest twist. */
static cs_status move_frames(cs_rod *r, const double *x, bool from_rest, cs_error *err)
{
    if (!cs_all_finite(x, (size_t)cs_rod_nvars(r)))
        return cs_error_set(err, CS_ERR_INVALID, "rod state contains NaN or Inf");
    if (from_rest) {
        memcpy(r->src_t, r->rest_t, sizeof(double) * 3 * (size_t)r->ne);
        memcpy(r->src_a, r->rest_d1, sizeof(double) * 3 * (size_t)r->ne);
        memcpy(r->ref_twist, rest_twist(r), sizeof(double) * (size_t)r->ni);
    }
    for (int64_t j = 0; j < r->ne; ++j) {
        csi_rod_frame f;
        if (!csi_rod_edge_frame(r, x, j, &f))
            return cs_error_set(err, CS_ERR_INVALID,
                                "rod edge %lld has zero length or reversed direction", (long long)j);
        v3_copy(f.t, r->src_t + 3 * j);
        v3_copy(f.a, r->src_a + 3 * j);
    }
    for (int64_t i = 1; i <= r->ni; ++i) {
        csi_rod_stencil s;
        if (!csi_rod_stencil_at(r, x, i, &s))
            return cs_error_set(err, CS_ERR_INVALID, "rod folds back at vertex %lld",
                                (long long)csi_rod_stencil_vertex(r, i));
        r->ref_twist[i - 1] = s.mref;
    }
    return CS_OK;
}

cs_status cs_rod_set_state(cs_rod *rod, const double *x, cs_error *err)
{
    return move_frames(rod, x, true, err);
}

cs_status cs_rod_update_frames(cs_rod *rod, const double *x, cs_error *err)
{
    return move_frames(rod, x, false, err);
}

/* ---------------------------------------------------------------------------------- */
/* Creation */

/* Normal of the plane holding all points, or false when the polyline is not planar
 * (or is straight). */
static bool plane_normal(const double *p, int64_t nv, double n[3])
{
    double e0[3], scale = 0;
    v3_sub(p + 3, p, e0);
    for (int64_t k = 1; k < nv; ++k) {
        double d[3];
        v3_sub(p + 3 * k, p, d);
        scale = fmax(scale, v3_norm(d));
    }
    bool found = false;
    for (int64_t k = 2; k < nv && !found; ++k) {
        double d[3];
        v3_sub(p + 3 * k, p, d);
        v3_cross(e0, d, n);
        found = v3_norm(n) > 1e-9 * scale * scale;
    }
    if (!found) return false;
    v3_normalize(n);
    for (int64_t k = 0; k < nv; ++k) {
        double d[3];
        v3_sub(p + 3 * k, p, d);
        if (fabs(v3_dot(d, n)) > 1e-9 * scale) return false;
    }
    /* Prefer the normal pointing to +z (then +y, +x) so planar input gets a predictable frame. */
    int k = fabs(n[2]) > 1e-12 ? 2 : (fabs(n[1]) > 1e-12 ? 1 : 0);
    if (n[k] < 0) v3_scale(n, -1, n);
    return true;
}

static cs_status validate_def(const cs_rod_def *def, cs_error *err)
{
    if (!def || def->nv < 2 || !def->rest_points || !def->props)
        return cs_error_set(err, CS_ERR_INVALID, "rod needs at least 2 rest points and edge properties");
    if (def->closed && def->nv < 3)
        return cs_error_set(err, CS_ERR_INVALID, "a closed rod needs at least 3 vertices, got %lld", (long long)def->nv);
    if (!cs_all_finite(def->rest_points, 3 * (size_t)def->nv))
        return cs_error_set(err, CS_ERR_INVALID, "rod rest points contain NaN or Inf");
    int64_t ne = def->closed ? def->nv : def->nv - 1, ni = def->closed ? def->nv : def->nv - 2;
    double prev[3] = {0, 0, 0}, first[3] = {0, 0, 0}; /* unit directions of the previous and first rest edges */
    for (int64_t j = 0; j < ne; ++j) {
        const cs_rod_edge_props *e = &def->props[j];
        double det = e->B[0] * e->B[2] - e->B[1] * e->B[1];
        if (!(e->EA > 0) || !(e->B[0] > 0) || !(e->B[2] > 0) || !(det > 0) || !(e->GJ > 0) ||
            !(e->rhoA >= 0) || !isfinite(e->EA + e->B[0] + e->B[1] + e->B[2] + e->GJ + e->rhoA))
            return cs_error_set(err, CS_ERR_INVALID,
                                "rod edge %lld: stiffness must be positive and finite", (long long)j);
        const double k[4] = {e->EA, e->B[0], e->B[2], e->GJ};
        for (int c = 0; c < 4; ++c)
            if (!(k[c] >= CS_ROD_STIFFNESS_MIN && k[c] <= CS_ROD_STIFFNESS_MAX))
                return cs_error_set(err, CS_ERR_INVALID, "rod edge %lld: stiffness %g is outside [%g, %g]",
                                    (long long)j, k[c], CS_ROD_STIFFNESS_MIN, CS_ROD_STIFFNESS_MAX);
        double d[3];
        v3_sub(def->rest_points + 3 * (j + 1 < def->nv ? j + 1 : 0), def->rest_points + 3 * j, d);
        if (!(v3_normalize(d) > 0))
            return cs_error_set(err, CS_ERR_INVALID, "rod edge %lld has zero rest length", (long long)j);
        /* A cusp: no frame can be transported through it. Checked before the rest twist, which a
         * caller that transports frames along the polyline (the linkage) computes as NaN there. */
        if (j > 0 && v3_dot(prev, d) <= -1.0 + 1e-12)
            return cs_error_set(err, CS_ERR_INVALID, "rod rest polyline folds back at vertex %lld", (long long)j);
        if (j == 0) v3_copy(d, first);
        v3_copy(d, prev);
    }
    if (def->closed && v3_dot(prev, first) <= -1.0 + 1e-12)
        return cs_error_set(err, CS_ERR_INVALID, "rod rest polyline folds back at vertex 0");
    if (def->rest_twist && !cs_all_finite(def->rest_twist, (size_t)ni))
        return cs_error_set(err, CS_ERR_INVALID, "rod rest twist contains NaN or Inf");
    return CS_OK;
}

/* Rest directors edge by edge from the first one: d̄^i = R(t̄^i, m̄_i) P(t̄^{i-1} → t̄^i) d̄^{i-1}
 * (thesis §2.1, "Bending Energy"); a ring's closing stencil takes no part. */
static void transport_rest_directors(cs_rod *r)
{
    double *t = r->rest_t, *d1 = r->rest_d1;
    for (int64_t j = 1; j < r->ne; ++j) { /* no cusp: validate_def */
        v3_transport(t + 3 * (j - 1), t + 3 * j, d1 + 3 * (j - 1), d1 + 3 * j);
        v3_rotate(t + 3 * j, rest_twist(r)[j - 1], d1 + 3 * j, d1 + 3 * j);
    }
}

/* Default rest twist of a ring: parallel transport of d1 once around the rest polygon comes back
 * turned about t^0 by the holonomy angle α (the twist the closing stencil measures with zero twist
 * elsewhere; Bergou et al. 2008 §4.2, "holonomy"); the same twist α/nv at every stencil closes the
 * material frame up without stress (parallel transport commutes with turns about the tangent, so
 * each stencil then measures α/nv). */
static void spread_holonomy(cs_rod *r)
{
    transport_rest_directors(r);
    const double *t = r->rest_t, *d1 = r->rest_d1;
    double u[3];
    v3_transport(t + 3 * (r->ne - 1), t, d1 + 3 * (r->ne - 1), u);
    double alpha = v3_signed_angle(u, d1, t);
    for (int64_t i = 0; i < r->ni; ++i) rest_twist(r)[i] = alpha / (double)r->ni;
}

/* Rest material frames: d1 on the first edge from rest_d2 (or the plane normal), then transported
 * with the rest twists (transport_rest_directors). */
static cs_status build_rest_frames(cs_rod *r, const cs_rod_def *def, cs_error *err)
{
    double *t = r->rest_t, *d1 = r->rest_d1;
    for (int64_t j = 0; j < r->ne; ++j) {
        edge_vector(r, r->rest_points, j, t + 3 * j);
        v3_normalize(t + 3 * j);
    }
    double d2[3];
    if (def->rest_d2) {
        v3_axpy(def->rest_d2, -v3_dot(def->rest_d2, t), t, d2);
        if (!(v3_normalize(d2) > 1e-12) || !cs_all_finite(d2, 3))
            return cs_error_set(err, CS_ERR_INVALID, "rod d2 direction is parallel to the first edge");
    } else if (!plane_normal(r->rest_points, r->nv, d2)) {
        v3_any_orthogonal(t, d2);
    }
    v3_cross(d2, t, d1); /* (t, d1, d2) right-handed: d1 = d2 × t */
    if (r->closed && !def->rest_twist) spread_holonomy(r);
    transport_rest_directors(r);
    return CS_OK;
}

static cs_rod *rod_alloc(int64_t nv, bool closed)
{
    cs_rod *r = cs_calloc(1, sizeof *r);
    if (!r) return NULL;
    r->nv = nv, r->ne = closed ? nv : nv - 1, r->ni = closed ? nv : nv - 2, r->closed = closed;
    r->terms = CS_ROD_ALL;
    size_t ne = (size_t)r->ne;
    r->rest_points = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    r->props = cs_malloc(sizeof(cs_rod_edge_props) * ne);
    r->p = cs_calloc((size_t)cs_rod_nparams(r), sizeof(double));
    r->rest_t = cs_malloc(sizeof(double) * 3 * ne);
    r->rest_d1 = cs_malloc(sizeof(double) * 3 * ne);
    r->src_t = cs_malloc(sizeof(double) * 3 * ne);
    r->src_a = cs_malloc(sizeof(double) * 3 * ne);
    r->ref_twist = cs_calloc((size_t)(r->ni > 0 ? r->ni : 1), sizeof(double));
    if (!r->rest_points || !r->props || !r->p || !r->rest_t || !r->rest_d1 || !r->src_t || !r->src_a ||
        !r->ref_twist)
        cs_rod_destroy(&r);
    return r;
}

cs_rod *cs_rod_create(const cs_rod_def *def, cs_error *err)
{
    if (validate_def(def, err) != CS_OK) return NULL;
    cs_rod *r = rod_alloc(def->nv, def->closed);
    if (!r) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory creating a rod of %lld vertices", (long long)def->nv);
        return NULL;
    }
    memcpy(r->rest_points, def->rest_points, sizeof(double) * 3 * (size_t)r->nv);
    memcpy(r->props, def->props, sizeof(cs_rod_edge_props) * (size_t)r->ne);
    if (def->rest_twist) memcpy(rest_twist(r), def->rest_twist, sizeof(double) * (size_t)r->ni);
    for (int64_t j = 0; j < r->ne; ++j) {
        double d[3];
        edge_vector(r, r->rest_points, j, d);
        rest_len(r)[j] = v3_norm(d);
        section_scale(r)[j] = 1.0;
    }
    if (build_rest_frames(r, def, err) != CS_OK) {
        cs_rod_destroy(&r);
        return NULL;
    }
    /* Initial state = rest state; rest curvatures measured in the rest material frames. */
    memcpy(r->src_t, r->rest_t, sizeof(double) * 3 * (size_t)r->ne);
    memcpy(r->src_a, r->rest_d1, sizeof(double) * 3 * (size_t)r->ne);
    memcpy(r->ref_twist, rest_twist(r), sizeof(double) * (size_t)r->ni);
    double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(r));
    if (!x) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        cs_rod_destroy(&r);
        return NULL;
    }
    cs_rod_rest_state(r, x);
    for (int64_t i = 1; i <= r->ni; ++i) {
        csi_rod_stencil s;
        csi_rod_stencil_at(r, x, i, &s);
        rest_kappa(r)[2 * (i - 1)] = s.kappa[0];
        rest_kappa(r)[2 * (i - 1) + 1] = s.kappa[1];
        r->ref_twist[i - 1] = s.mref;
    }
    cs_free(x);
    return r;
}

void cs_rod_destroy(cs_rod **rod)
{
    if (!rod || !*rod) return;
    cs_rod *r = *rod;
    cs_free(r->rest_points), cs_free(r->props), cs_free(r->p), cs_free(r->rest_t), cs_free(r->rest_d1);
    cs_free(r->src_t), cs_free(r->src_a), cs_free(r->ref_twist);
    cs_free(r);
    *rod = NULL;
}

cs_rod *cs_rod_clone(const cs_rod *rod, cs_error *err)
{
    cs_rod *r = rod_alloc(rod->nv, rod->closed);
    if (!r) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory cloning a rod");
        return NULL;
    }
    size_t ne = (size_t)rod->ne;
    memcpy(r->rest_points, rod->rest_points, sizeof(double) * 3 * (size_t)rod->nv);
    memcpy(r->props, rod->props, sizeof(cs_rod_edge_props) * ne);
    memcpy(r->p, rod->p, sizeof(double) * (size_t)cs_rod_nparams(rod));
    memcpy(r->rest_t, rod->rest_t, sizeof(double) * 3 * ne);
    memcpy(r->rest_d1, rod->rest_d1, sizeof(double) * 3 * ne);
    memcpy(r->src_t, rod->src_t, sizeof(double) * 3 * ne);
    memcpy(r->src_a, rod->src_a, sizeof(double) * 3 * ne);
    memcpy(r->ref_twist, rod->ref_twist, sizeof(double) * (size_t)(rod->ni > 0 ? rod->ni : 0));
    r->terms = rod->terms;
    return r;
}

void cs_rod_params_get(const cs_rod *rod, double *p)
{
    memcpy(p, rod->p, sizeof(double) * (size_t)cs_rod_nparams(rod));
}

cs_status cs_rod_params_set(cs_rod *rod, const double *p, cs_error *err)
{
    if (!cs_all_finite(p, (size_t)cs_rod_nparams(rod)))
        return cs_error_set(err, CS_ERR_INVALID, "rod rest parameters contain NaN or Inf");
    for (int64_t j = 0; j < rod->ne; ++j)
        if (!(p[j] > 0) || !(p[param_scale(rod, j)] > 0))
            return cs_error_set(err, CS_ERR_INVALID,
                                "rod edge %lld: rest length and section scale must be positive",
                                (long long)j);
    memcpy(rod->p, p, sizeof(double) * (size_t)cs_rod_nparams(rod));
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Stiffness of a vertex stencil: B_i and GJ_i averaged over the two edges (scaled by s⁴),
 * Voronoi rest length ℓ̄_i = (l̄^{i-1} + l̄^i)/2. */
void csi_rod_vertex_stiffness(const cs_rod *r, int64_t i, double B[3], double *GJ, double *lbar)
{
    const double *s = section_scale(r);
    int64_t e[2];
    stencil_edges(r, i, e);
    double s0 = s[e[0]] * s[e[0]], s1 = s[e[1]] * s[e[1]]; /* pow(s, 4) costs a libm call per stencil */
    double w0 = 0.5 * s0 * s0, w1 = 0.5 * s1 * s1;
    const cs_rod_edge_props *p0 = &r->props[e[0]], *p1 = &r->props[e[1]];
    double wb = (r->terms & CS_ROD_BEND) ? 1.0 : 0.0, wt = (r->terms & CS_ROD_TWIST) ? 1.0 : 0.0;
    for (int k = 0; k < 3; ++k) B[k] = wb * (w0 * p0->B[k] + w1 * p1->B[k]);
    *GJ = wt * (w0 * p0->GJ + w1 * p1->GJ);
    *lbar = 0.5 * (rest_len(r)[e[0]] + rest_len(r)[e[1]]);
}

/* EA of edge j, or 0 when stretching is switched off. */
static double stretch_stiffness(const cs_rod *r, int64_t j)
{
    return (r->terms & CS_ROD_STRETCH) ? r->props[j].EA : 0.0;
}

static double stretch_energy_edge(const cs_rod *r, const double *x, int64_t j)
{
    double e[3];
    edge_vector(r, x, j, e);
    double lb = rest_len(r)[j], s = section_scale(r)[j];
    double strain = v3_norm(e) / lb - 1.0;
    return 0.5 * stretch_stiffness(r, j) * s * s * strain * strain * lb;
}

double cs_rod_energy(const cs_rod *rod, const double *x, cs_rod_energy_terms *terms)
{
    cs_rod_energy_terms t = {0, 0, 0};
    for (int64_t j = 0; j < rod->ne; ++j) t.stretch += stretch_energy_edge(rod, x, j);
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i) {
        csi_rod_stencil s;
        if (!walk_next(rod, x, i, &w, &s)) {
            t.bend = INFINITY; /* degenerate geometry: infinitely bad for a line search */
            break;
        }
        double B[3], GJ, lb;
        csi_rod_vertex_stiffness(rod, i, B, &GJ, &lb);
        const double *kb = rest_kappa(rod) + 2 * (i - 1);
        double d0 = s.kappa[0] - kb[0], d1 = s.kappa[1] - kb[1], dm = s.m - rest_twist(rod)[i - 1];
        t.bend += 0.5 * (B[0] * d0 * d0 + 2 * B[1] * d0 * d1 + B[2] * d1 * d1) / lb;
        t.twist += 0.5 * GJ * dm * dm / lb;
    }
    if (terms) *terms = t;
    return t.stretch + t.bend + t.twist;
}

/* ---------------------------------------------------------------------------------- */
/* Local derivatives of a vertex stencil in y = (e0, e1, θ0, θ1). */

typedef double mat3[3][3];

static void cross_matrix(const double w[3], double s, mat3 m)
{
    m[0][0] = 0, m[0][1] = -s * w[2], m[0][2] = s * w[1];
    m[1][0] = s * w[2], m[1][1] = 0, m[1][2] = -s * w[0];
    m[2][0] = -s * w[1], m[2][1] = s * w[0], m[2][2] = 0;
}

/* ∂κb/∂e0 and ∂κb/∂e1 with κb = 2 e0×e1 / (l0 l1 + e0·e1):
 * ∂κb/∂e0 = (-2[e1]× - κb (l1 t0 + e1)ᵀ)/d, ∂κb/∂e1 = (2[e0]× - κb (l0 t1 + e0)ᵀ)/d. */
static void kb_jacobian(const csi_rod_stencil *s, mat3 dk[2])
{
    const csi_rod_frame *f0 = &s->f[0], *f1 = &s->f[1];
    double d = f0->l * f1->l + v3_dot(f0->e, f1->e);
    double g0[3], g1[3];
    v3_axpy(f1->e, f1->l, f0->t, g0);
    v3_axpy(f0->e, f0->l, f1->t, g1);
    cross_matrix(f1->e, -2.0, dk[0]);
    cross_matrix(f0->e, 2.0, dk[1]);
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            dk[0][a][b] = (dk[0][a][b] - s->kb[a] * g0[b]) / d;
            dk[1][a][b] = (dk[1][a][b] - s->kb[a] * g1[b]) / d;
        }
}

/* out += c * Mᵀ v for a 3x3 M. */
static void mtv_add(mat3 m, const double v[3], double c, double *out)
{
    for (int b = 0; b < 3; ++b) out[b] += c * (m[0][b] * v[0] + m[1][b] * v[1] + m[2][b] * v[2]);
}

/* Hessian (6x6, into the top-left of an 8x8) of w·κb for fixed w:
 * f = 2ν/d, ν = w·(e0×e1), d = l0 l1 + e0·e1,
 * ∇²f = 2∇²ν/d - 2(∇ν∇dᵀ + ∇d∇νᵀ)/d² - 2ν∇²d/d² + 4ν∇d∇dᵀ/d³. */
static void kb_hessian_add(const csi_rod_stencil *s, const double w[3], double c, double H[8][8])
{
    const csi_rod_frame *f0 = &s->f[0], *f1 = &s->f[1];
    double d = f0->l * f1->l + v3_dot(f0->e, f1->e);
    double e01[3];
    v3_cross(f0->e, f1->e, e01);
    double nu = v3_dot(w, e01);
    double gn[6], gd[6];
    v3_cross(f1->e, w, gn);
    v3_cross(w, f0->e, gn + 3);
    v3_axpy(f1->e, f1->l, f0->t, gd);
    v3_axpy(f0->e, f0->l, f1->t, gd + 3);
    mat3 wx;
    cross_matrix(w, 1.0, wx);
    /* v_ab = 2 ∂²ν/d − 2 (∂ν ∂d + ∂d ∂ν)/d² − 2 ν ∂²d/d² + 4 ν ∂d ∂d/d³, by blocks of (e0, e1): the
     * rank-two terms everywhere, ∂²ν = ∓[w]× off the diagonal blocks, ∂²d = (l1/l0)(I − t0 t0ᵀ),
     * (l0/l1)(I − t1 t1ᵀ) on them and t0 t1ᵀ + I, t1 t0ᵀ + I off them. */
    double id = 1.0 / d, a1 = 2 * c * id, a2 = -2 * c * id * id, a3 = 4 * c * nu * id * id * id, a4 = -2 * c * nu * id * id;
    for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) H[a][b] += a2 * (gn[a] * gd[b] + gd[a] * gn[b]) + a3 * gd[a] * gd[b];
    double r0 = a4 * f1->l / f0->l, r1 = a4 * f0->l / f1->l;
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) {
            double dik = i == k ? a4 : 0.0;
            H[i][k] += (i == k ? r0 : 0.0) - r0 * f0->t[i] * f0->t[k];
            H[3 + i][3 + k] += (i == k ? r1 : 0.0) - r1 * f1->t[i] * f1->t[k];
            H[i][3 + k] += -a1 * wx[i][k] + a4 * f0->t[i] * f1->t[k] + dik;
            H[3 + i][k] += a1 * wx[i][k] + a4 * f1->t[i] * f0->t[k] + dik;
        }
}

/* Gradients in y (8 entries each) of the curvature κb·Σ_j c_j (d2^j, −d1^j) for edge weights c:
 * (½, ½) is the averaged κ_i of the energy, (1, 0) and (0, 1) are the edges' own κ^j of the stress
 * (include/cshell/stress.h). Director variations vanish against κb (κb ⟂ t), so only ∂κb enters the
 * e-part; ∂d1/∂θ = d2, ∂d2/∂θ = −d1. With c = ½ this is bitwise ½ (the sum of the edges' terms). */
static void curvature_gradients(const csi_rod_stencil *s, mat3 dk[2], const double c[2], double gk[2][8])
{
    double W1[3], W2[3];
    for (int k = 0; k < 3; ++k) {
        W1[k] = c[0] * s->f[0].d2[k] + c[1] * s->f[1].d2[k];
        W2[k] = -(c[0] * s->f[0].d1[k] + c[1] * s->f[1].d1[k]);
    }
    memset(gk, 0, sizeof(double) * 16);
    for (int j = 0; j < 2; ++j) {
        mtv_add(dk[j], W1, 1.0, gk[0] + 3 * j);
        mtv_add(dk[j], W2, 1.0, gk[1] + 3 * j);
        gk[0][6 + j] = -c[j] * v3_dot(s->kb, s->f[j].d1);
        gk[1][6 + j] = -c[j] * v3_dot(s->kb, s->f[j].d2);
    }
}

/* Gradient of the twist m in y: ∂m/∂e_j = κb / (2 l_j) (Bergou 2010 §5), ∂m/∂θ0 = -1, ∂m/∂θ1 = 1. */
static void twist_gradient(const csi_rod_stencil *s, double gm[8])
{
    for (int j = 0; j < 2; ++j) v3_scale(s->kb, 0.5 / s->f[j].l, gm + 3 * j);
    gm[6] = -1, gm[7] = 1;
}

/* Gradients of κ1, κ2 (the averaged material curvature) and m in y (8 entries each). */
static void stencil_gradients(const csi_rod_stencil *s, mat3 dk[2], double gk[2][8], double gm[8])
{
    static const double half[2] = {0.5, 0.5};
    curvature_gradients(s, dk, half, gk);
    twist_gradient(s, gm);
}

void csi_rod_stencil_strain_gradients(const csi_rod_stencil *s, double gk[2][2][8], double gm[8])
{
    static const double unit[2][2] = {{1, 0}, {0, 1}};
    mat3 dk[2];
    kb_jacobian(s, dk);
    for (int j = 0; j < 2; ++j) curvature_gradients(s, dk, unit[j], gk[j]);
    twist_gradient(s, gm);
}

/* H += Σ_k μ_k ∇²κ_k: second derivatives of the material curvature, combined with the
 * bending moments μ. Uses the exact second derivative of a time-parallel transported
 * director at its source, κb·∂²d/∂e² = -(d κbᵀ + κb dᵀ)/(2 l²), with c^j = μ1 d2^j - μ2 d1^j
 * (combined director), s^j = μ1 d1^j + μ2 d2^j (its θ-derivative up to sign). */
static void curvature_hessian_add(const csi_rod_stencil *st, mat3 dk[2], const double mu[2], double H[8][8])
{
    double c[2][3], sj[2][3], C[3];
    for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 3; ++k) {
            c[j][k] = mu[0] * st->f[j].d2[k] - mu[1] * st->f[j].d1[k];
            sj[j][k] = mu[0] * st->f[j].d1[k] + mu[1] * st->f[j].d2[k];
        }
    v3_add(c[0], c[1], C);
    kb_hessian_add(st, C, 0.5, H);
    for (int a = 0; a < 2; ++a) {
        for (int j = 0; j < 2; ++j) {
            /* ½ (∂κb/∂e_a)ᵀ ∂c^j/∂e_j with ∂c^j/∂e_j = -t_j c^jᵀ / l_j, plus its transpose. */
            double u[3] = {0, 0, 0};
            mtv_add(dk[a], st->f[j].t, -0.5 / st->f[j].l, u);
            for (int p = 0; p < 3; ++p)
                for (int q = 0; q < 3; ++q) {
                    H[3 * a + p][3 * j + q] += u[p] * c[j][q];
                    H[3 * j + q][3 * a + p] += u[p] * c[j][q];
                }
            /* e-θ: ½ (∂κb/∂e_a)ᵀ (-s^j). */
            double v[3] = {0, 0, 0};
            mtv_add(dk[a], sj[j], -0.5, v);
            for (int p = 0; p < 3; ++p) {
                H[3 * a + p][6 + j] += v[p];
                H[6 + j][3 * a + p] += v[p];
            }
        }
    }
    for (int j = 0; j < 2; ++j) {
        double l2 = st->f[j].l * st->f[j].l;
        for (int p = 0; p < 3; ++p)
            for (int q = 0; q < 3; ++q)
                H[3 * j + p][3 * j + q] -= 0.25 / l2 * (c[j][p] * st->kb[q] + st->kb[p] * c[j][q]);
        H[6 + j][6 + j] -= 0.5 * v3_dot(st->kb, c[j]);
    }
}

/* H += c ∇²m. At the source frames the Hessian of the reference twist is the symmetric
 * part of the Jacobian of the gradient field (κb/(2 l0), κb/(2 l1)): the antisymmetric
 * part is the holonomy of time-parallel transport, absent for fixed source frames. */
static void twist_hessian_add(const csi_rod_stencil *s, mat3 dk[2], double c, double H[8][8])
{
    double J[6][6];
    for (int r = 0; r < 2; ++r)       /* gradient block of e_r */
        for (int q = 0; q < 2; ++q) { /* derivative with respect to e_q */
            double ir = 0.5 / s->f[r].l;
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) {
                    double v = ir * dk[q][a][b];
                    if (r == q) v -= s->kb[a] * s->f[r].t[b] * ir / s->f[r].l;
                    J[3 * r + a][3 * q + b] = v;
                }
        }
    for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) H[a][b] += 0.5 * c * (J[a][b] + J[b][a]);
}

/* Energy, gradient and (optionally) Hessian of bending + twisting at vertex i, in y. */
static double vertex_local(const cs_rod *r, const csi_rod_stencil *s, int64_t i, double g[8], double (*H)[8])
{
    double B[3], GJ, lb;
    csi_rod_vertex_stiffness(r, i, B, &GJ, &lb);
    const double *kbar = rest_kappa(r) + 2 * (i - 1);
    double dk0 = s->kappa[0] - kbar[0], dk1 = s->kappa[1] - kbar[1];
    double dm = s->m - rest_twist(r)[i - 1];
    double mu[2] = {(B[0] * dk0 + B[1] * dk1) / lb, (B[1] * dk0 + B[2] * dk1) / lb};
    double tq = GJ * dm / lb;
    mat3 dk[2];
    double gk[2][8], gm[8];
    kb_jacobian(s, dk);
    stencil_gradients(s, dk, gk, gm);
    for (int a = 0; a < 8; ++a) g[a] = mu[0] * gk[0][a] + mu[1] * gk[1][a] + tq * gm[a];
    if (H) {
        for (int a = 0; a < 8; ++a)
            for (int b = 0; b < 8; ++b)
                H[a][b] = (B[0] * gk[0][a] * gk[0][b] + B[1] * (gk[0][a] * gk[1][b] + gk[1][a] * gk[0][b]) +
                           B[2] * gk[1][a] * gk[1][b] + GJ * gm[a] * gm[b]) / lb;
        curvature_hessian_add(s, dk, mu, H);
        twist_hessian_add(s, dk, tq, H);
    }
    return 0.5 * (mu[0] * dk0 + mu[1] * dk1) + 0.5 * tq * dm;
}

/* ---------------------------------------------------------------------------------- */
/* Mapping local stencil variables to rod variables */

/* Rod variable indices of the 11 stencil variables (x_{i-1}, x_i, x_{i+1}, θ^{i-1}, θ^i). */
static void vertex_indices(const cs_rod *r, int64_t i, int64_t idx[11])
{
    int64_t e1 = csi_rod_stencil_edge(r, i);
    int64_t v[3] = {i - 1, csi_rod_stencil_vertex(r, i), csi_rod_edge_head(r, e1)};
    for (int k = 0; k < 9; ++k) idx[k] = 3 * v[k / 3] + k % 3;
    idx[9] = 3 * r->nv + i - 1, idx[10] = 3 * r->nv + e1;
}

/* g11 = Sᵀ g8 where e0 = x_i - x_{i-1}, e1 = x_{i+1} - x_i. */
static void expand_gradient(const double g[8], double out[11])
{
    for (int c = 0; c < 3; ++c) {
        out[c] = -g[c];
        out[3 + c] = g[c] - g[3 + c];
        out[6 + c] = g[3 + c];
    }
    out[9] = g[6], out[10] = g[7];
}

void csi_rod_stencil_gradient_add(const cs_rod *r, int64_t i, const double g8[8], double *g)
{
    double g11[11];
    int64_t idx[11];
    expand_gradient(g8, g11);
    vertex_indices(r, i, idx);
    for (int k = 0; k < 11; ++k) g[idx[k]] += g11[k];
}

/* y8 = S w11 (the edge-variable view of a vertex-variable vector). */
static void restrict_vector(const double w[11], double y[8])
{
    for (int c = 0; c < 3; ++c) {
        y[c] = w[3 + c] - w[c];
        y[3 + c] = w[6 + c] - w[3 + c];
    }
    y[6] = w[9], y[7] = w[10];
}

/* H11 = Sᵀ H8 S, written out by blocks: vertex 0 sees −e0, vertex 1 sees e0 − e1, vertex 2
 * sees e1, so with H_pq the 3x3 blocks of edges p, q and h_p the edge-θ columns:
 *   out_00 = H00, out_01 = H01 − H00, out_02 = −H01, out_11 = H00 − H01 − H10 + H11,
 *   out_12 = H01 − H11, out_22 = H11; θ columns −h0, h0 − h1, h1 (the loop form with signs
 * cost 4% of a linkage deployment). */
static void expand_hessian(double H[8][8], double out[11][11])
{
    for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
            double h00 = H[a][b], h01 = H[a][3 + b], h10 = H[3 + a][b], h11 = H[3 + a][3 + b];
            out[a][b] = h00;
            out[a][3 + b] = h01 - h00;
            out[a][6 + b] = -h01;
            out[3 + a][b] = h10 - h00;
            out[3 + a][3 + b] = h00 - h01 - h10 + h11;
            out[3 + a][6 + b] = h01 - h11;
            out[6 + a][b] = -h10;
            out[6 + a][3 + b] = h10 - h11;
            out[6 + a][6 + b] = h11;
        }
        for (int k = 0; k < 2; ++k) {
            double c0 = H[a][6 + k], c1 = H[3 + a][6 + k], r0 = H[6 + k][a], r1 = H[6 + k][3 + a];
            out[a][9 + k] = -c0, out[3 + a][9 + k] = c0 - c1, out[6 + a][9 + k] = c1;
            out[9 + k][a] = -r0, out[9 + k][3 + a] = r0 - r1, out[9 + k][6 + a] = r1;
        }
    }
    for (int k = 0; k < 2; ++k)
        for (int m = 0; m < 2; ++m) out[9 + k][9 + m] = H[6 + k][6 + m];
}

/* Stretching of edge j: gradient in e, EA s² (l/l̄ - 1) t, and Hessian
 * EA s² [ t tᵀ / l̄ + (l/l̄ - 1)(I - t tᵀ)/l ]. */
static void stretch_local(const cs_rod *r, const double *x, int64_t j, double g[3], mat3 H)
{
    double e[3];
    edge_vector(r, x, j, e);
    double l = v3_norm(e), lb = rest_len(r)[j], s = section_scale(r)[j];
    double k = stretch_stiffness(r, j) * s * s, t[3];
    v3_scale(e, 1.0 / l, t);
    v3_scale(t, k * (l / lb - 1.0), g);
    if (!H) return;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            double tt = t[a] * t[b];
            H[a][b] = k * (tt / lb + (l / lb - 1.0) * ((a == b) - tt) / l);
        }
}

void cs_rod_gradient_add(const cs_rod *rod, const double *x, double *g)
{
    for (int64_t j = 0; j < rod->ne; ++j) {
        double ge[3];
        stretch_local(rod, x, j, ge, NULL);
        int64_t h = csi_rod_edge_head(rod, j);
        for (int c = 0; c < 3; ++c) {
            g[3 * j + c] -= ge[c];
            g[3 * h + c] += ge[c];
        }
    }
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i) {
        csi_rod_stencil s;
        if (!walk_next(rod, x, i, &w, &s)) continue;
        double gl[8];
        vertex_local(rod, &s, i, gl, NULL);
        csi_rod_stencil_gradient_add(rod, i, gl, g);
    }
}

int64_t cs_rod_hessian_pattern_pairs(const cs_rod *rod, int64_t *rows, int64_t *cols)
{
    int64_t n = 0;
    int64_t idx[11];
    /* Edge blocks (also covers a rod of one edge) and θ diagonals. */
    for (int64_t j = 0; j < rod->ne; ++j) {
        edge_indices(rod, j, idx);
        for (int a = 0; a < 6; ++a)
            for (int b = a; b < 6; ++b) {
                if (rows) rows[n] = idx[a], cols[n] = idx[b];
                ++n;
            }
        if (rows) rows[n] = cols[n] = cs_rod_theta_index(rod, j);
        ++n;
    }
    for (int64_t i = 1; i <= rod->ni; ++i) {
        vertex_indices(rod, i, idx);
        for (int a = 0; a < 11; ++a)
            for (int b = a; b < 11; ++b) {
                if (rows) rows[n] = idx[a], cols[n] = idx[b];
                ++n;
            }
    }
    return n;
}

cs_sparse *cs_rod_hessian_pattern(const cs_rod *rod, cs_error *err)
{
    int64_t m = cs_rod_hessian_pattern_pairs(rod, NULL, NULL);
    int64_t *rows = cs_malloc(sizeof(int64_t) * (size_t)m), *cols = cs_malloc(sizeof(int64_t) * (size_t)m);
    cs_sparse *h = NULL;
    if (rows && cols) {
        cs_rod_hessian_pattern_pairs(rod, rows, cols);
        h = cs_sparse_create(cs_rod_nvars(rod), m, rows, cols, err);
    } else {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory building the rod Hessian pattern");
    }
    cs_free(rows), cs_free(cols);
    return h;
}

static void map_indices(const int64_t *map, int k, int64_t *idx)
{
    if (!map) return;
    for (int a = 0; a < k; ++a) idx[a] = map[idx[a]];
}

void cs_rod_hessian_add(const cs_rod *rod, const double *x, const int64_t *map, cs_sparse *h)
{
    for (int64_t j = 0; j < rod->ne; ++j) {
        double ge[3], blk[36];
        mat3 He;
        stretch_local(rod, x, j, ge, He);
        for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b) blk[6 * a + b] = ((a < 3) == (b < 3) ? 1 : -1) * He[a % 3][b % 3];
        int64_t idx[6];
        edge_indices(rod, j, idx);
        map_indices(map, 6, idx);
        cs_sparse_add_block(h, 6, idx, blk);
    }
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i) {
        csi_rod_stencil s;
        if (!walk_next(rod, x, i, &w, &s)) continue;
        double gl[8], Hl[8][8], H11[11][11];
        int64_t idx[11];
        vertex_local(rod, &s, i, gl, Hl);
        expand_hessian(Hl, H11);
        vertex_indices(rod, i, idx);
        map_indices(map, 11, idx);
        cs_sparse_add_block(h, 11, idx, &H11[0][0]);
    }
}

int64_t csi_rod_hessian_npos(const cs_rod *rod) { return 36 * rod->ne + 121 * rod->ni; }

/* Positions of cs_rod_hessian_add's block entries in h (same rule as cs_sparse_add_block:
 * entry (r, c) goes to the stored upper triangle when idx[c] >= idx[r], else -1). */
void csi_rod_hessian_positions(const cs_rod *rod, const int64_t *map, const cs_sparse *h, int64_t *pos)
{
    int64_t n = 0, idx[11];
    for (int64_t j = 0; j < rod->ne; ++j) {
        edge_indices(rod, j, idx);
        map_indices(map, 6, idx);
        for (int r = 0; r < 6; ++r)
            for (int c = 0; c < 6; ++c)
                pos[n++] = (idx[r] >= 0 && idx[c] >= idx[r]) ? cs_sparse_find(h, idx[r], idx[c]) : -1;
    }
    for (int64_t i = 1; i <= rod->ni; ++i) {
        vertex_indices(rod, i, idx);
        map_indices(map, 11, idx);
        for (int r = 0; r < 11; ++r)
            for (int c = 0; c < 11; ++c)
                pos[n++] = (idx[r] >= 0 && idx[c] >= idx[r]) ? cs_sparse_find(h, idx[r], idx[c]) : -1;
    }
}

/* cs_rod_hessian_add through precomputed positions (csi_rod_hessian_positions) into the value
 * array hv, and (g != NULL) cs_rod_gradient_add in the same pass: same terms, same order of
 * summation, hence the same bits as the two separate calls, with one stencil walk. */
void csi_rod_hessian_gradient_add_at(const cs_rod *rod, const double *x, const int64_t *pos, double *hv, double *g)
{
    int64_t n = 0;
    for (int64_t j = 0; j < rod->ne; ++j, n += 36) {
        double ge[3];
        mat3 He;
        stretch_local(rod, x, j, ge, He);
        for (int a = 0; a < 6; ++a)
            for (int b = 0; b < 6; ++b) {
                int64_t p = pos[n + 6 * a + b];
                if (p >= 0) hv[p] += ((a < 3) == (b < 3) ? 1 : -1) * He[a % 3][b % 3];
            }
        int64_t h = csi_rod_edge_head(rod, j);
        if (g)
            for (int c = 0; c < 3; ++c) {
                g[3 * j + c] -= ge[c];
                g[3 * h + c] += ge[c];
            }
    }
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i, n += 121) {
        csi_rod_stencil s;
        if (!walk_next(rod, x, i, &w, &s)) continue;
        double gl[8], Hl[8][8], H11[11][11];
        vertex_local(rod, &s, i, gl, Hl);
        expand_hessian(Hl, H11);
        const double *hb = &H11[0][0];
        for (int k = 0; k < 121; ++k)
            if (pos[n + k] >= 0) hv[pos[n + k]] += hb[k];
        if (g) csi_rod_stencil_gradient_add(rod, i, gl, g);
    }
}

/* ---------------------------------------------------------------------------------- */
/* Mixed derivatives ∂²E/∂x∂p */

/* Columns of ∂g_y/∂p for vertex stencil i (y-space, 8 rows) over its 7 local parameters
 * (κ̄1, κ̄2, m̄, l̄^{i-1}, l̄^i, s^{i-1}, s^i), and their global parameter indices. */
static bool vertex_mixed(const cs_rod *r, const double *x, int64_t i, double M[7][8], int64_t pidx[7])
{
    csi_rod_stencil s;
    if (!csi_rod_stencil_at(r, x, i, &s)) return false;
    double B[3], GJ, lb;
    csi_rod_vertex_stiffness(r, i, B, &GJ, &lb);
    const double *kbar = rest_kappa(r) + 2 * (i - 1), *sc = section_scale(r);
    double dk[2] = {s.kappa[0] - kbar[0], s.kappa[1] - kbar[1]};
    double dm = s.m - rest_twist(r)[i - 1];
    mat3 dkb[2];
    double gk[2][8], gm[8], g[8];
    kb_jacobian(&s, dkb);
    stencil_gradients(&s, dkb, gk, gm);
    vertex_local(r, &s, i, g, NULL);
    int64_t e[2];
    stencil_edges(r, i, e);
    for (int a = 0; a < 8; ++a) {
        M[0][a] = -(B[0] * gk[0][a] + B[1] * gk[1][a]) / lb;
        M[1][a] = -(B[1] * gk[0][a] + B[2] * gk[1][a]) / lb;
        M[2][a] = -GJ * gm[a] / lb;
        M[3][a] = M[4][a] = -0.5 * g[a] / lb; /* E ∝ 1/ℓ̄, ℓ̄ = (l̄^{i-1} + l̄^i)/2 */
        for (int j = 0; j < 2; ++j) {
            const cs_rod_edge_props *p = &r->props[e[j]];
            double w = 2.0 * pow(sc[e[j]], 3); /* ∂(½ s⁴)/∂s */
            double wb = (r->terms & CS_ROD_BEND) ? w : 0.0, wt = (r->terms & CS_ROD_TWIST) ? w : 0.0;
            double m0 = wb * (p->B[0] * dk[0] + p->B[1] * dk[1]) / lb;
            double m1 = wb * (p->B[1] * dk[0] + p->B[2] * dk[1]) / lb;
            M[5 + j][a] = m0 * gk[0][a] + m1 * gk[1][a] + wt * p->GJ * dm / lb * gm[a];
        }
    }
    pidx[0] = param_kappa(r, i), pidx[1] = pidx[0] + 1, pidx[2] = param_twist(r, i);
    pidx[3] = e[0], pidx[4] = e[1], pidx[5] = param_scale(r, e[0]), pidx[6] = param_scale(r, e[1]);
    return true;
}

/* ∂g_e/∂l̄ and ∂g_e/∂s for the stretching of edge j (e-space). */
static void stretch_mixed(const cs_rod *r, const double *x, int64_t j, double M[2][3])
{
    double e[3];
    edge_vector(r, x, j, e);
    double l = v3_norm(e), lb = rest_len(r)[j], s = section_scale(r)[j], EA = stretch_stiffness(r, j);
    for (int c = 0; c < 3; ++c) {
        double t = e[c] / l;
        M[0][c] = -EA * s * s * l / (lb * lb) * t;
        M[1][c] = 2 * EA * s * (l / lb - 1.0) * t;
    }
}

/* Shared driver: for each stencil, out_x += M dp (jvp) or out_p += Mᵀ S w (vjp). */
static void mixed_apply(const cs_rod *rod, const double *x, const double *in, double *out, bool vjp)
{
    for (int64_t j = 0; j < rod->ne; ++j) {
        double M[2][3];
        stretch_mixed(rod, x, j, M);
        int64_t pj[2] = {j, param_scale(rod, j)}, h = csi_rod_edge_head(rod, j);
        for (int k = 0; k < 2; ++k)
            for (int c = 0; c < 3; ++c) {
                if (vjp) out[pj[k]] += M[k][c] * (in[3 * h + c] - in[3 * j + c]);
                else {
                    out[3 * j + c] -= M[k][c] * in[pj[k]];
                    out[3 * h + c] += M[k][c] * in[pj[k]];
                }
            }
    }
    for (int64_t i = 1; i <= rod->ni; ++i) {
        double M[7][8], w11[11], y[8], g11[11];
        int64_t pidx[7], idx[11];
        if (!vertex_mixed(rod, x, i, M, pidx)) continue;
        vertex_indices(rod, i, idx);
        if (vjp) {
            for (int k = 0; k < 11; ++k) w11[k] = in[idx[k]];
            restrict_vector(w11, y);
            for (int k = 0; k < 7; ++k) {
                double acc = 0;
                for (int a = 0; a < 8; ++a) acc += M[k][a] * y[a];
                out[pidx[k]] += acc;
            }
        } else {
            for (int a = 0; a < 8; ++a) {
                y[a] = 0;
                for (int k = 0; k < 7; ++k) y[a] += M[k][a] * in[pidx[k]];
            }
            expand_gradient(y, g11);
            for (int k = 0; k < 11; ++k) out[idx[k]] += g11[k];
        }
    }
}

void cs_rod_mixed_jvp(const cs_rod *rod, const double *x, const double *dp, double *out_x)
{
    mixed_apply(rod, x, dp, out_x, false);
}

void cs_rod_mixed_vjp(const cs_rod *rod, const double *x, const double *w, double *out_p)
{
    mixed_apply(rod, x, w, out_p, true);
}

/* ---------------------------------------------------------------------------------- */
/* Gradient with respect to the rest parameters, ∂E/∂p at fixed x and frames */

/* Stretching of edge j, E = ½ EA s² (l − l̄)²/l̄: ∂E/∂l̄ = ½ EA s² (1 − l²/l̄²),
 * ∂E/∂s = EA s (l/l̄ − 1)² l̄. */
static void stretch_param_gradient(const cs_rod *r, const double *x, int64_t j, double *gp)
{
    double e[3];
    edge_vector(r, x, j, e);
    double l = v3_norm(e), lb = rest_len(r)[j], s = section_scale(r)[j], k = stretch_stiffness(r, j);
    double strain = l / lb - 1.0;
    gp[j] += 0.5 * k * s * s * (1.0 - (l * l) / (lb * lb));
    gp[param_scale(r, j)] += k * s * strain * strain * lb;
}

/* Bending and twisting at vertex i, E = ½ Δκᵀ B Δκ / ℓ̄ + ½ GJ Δm² / ℓ̄ with B, GJ the averages
 * ½ Σ_j s_j⁴ (B_j, GJ_j): ∂E/∂κ̄ = −B Δκ/ℓ̄, ∂E/∂m̄ = −GJ Δm/ℓ̄, ∂E/∂l̄ = −E/(2ℓ̄) for both
 * edges (ℓ̄ = (l̄^{i−1} + l̄^i)/2), ∂E/∂s_j = 2 s_j³ (½ Δκᵀ B_j Δκ + ½ GJ_j Δm²)/ℓ̄. */
static void vertex_param_gradient(const cs_rod *r, const csi_rod_stencil *st, int64_t i, double *gp)
{
    double B[3], GJ, lb;
    csi_rod_vertex_stiffness(r, i, B, &GJ, &lb);
    const double *kbar = rest_kappa(r) + 2 * (i - 1), *sc = section_scale(r);
    double dk0 = st->kappa[0] - kbar[0], dk1 = st->kappa[1] - kbar[1], dm = st->m - rest_twist(r)[i - 1];
    double mu0 = (B[0] * dk0 + B[1] * dk1) / lb, mu1 = (B[1] * dk0 + B[2] * dk1) / lb, tq = GJ * dm / lb;
    double e = 0.5 * (mu0 * dk0 + mu1 * dk1) + 0.5 * tq * dm;
    gp[param_kappa(r, i)] -= mu0;
    gp[param_kappa(r, i) + 1] -= mu1;
    gp[param_twist(r, i)] -= tq;
    int64_t ed[2];
    stencil_edges(r, i, ed);
    gp[ed[0]] -= 0.5 * e / lb;
    gp[ed[1]] -= 0.5 * e / lb;
    double wb = (r->terms & CS_ROD_BEND) ? 1.0 : 0.0, wt = (r->terms & CS_ROD_TWIST) ? 1.0 : 0.0;
    for (int j = 0; j < 2; ++j) {
        const cs_rod_edge_props *p = &r->props[ed[j]];
        double sj = sc[ed[j]];
        double eb = 0.5 * (p->B[0] * dk0 * dk0 + 2 * p->B[1] * dk0 * dk1 + p->B[2] * dk1 * dk1);
        gp[param_scale(r, ed[j])] += 2 * sj * sj * sj * (wb * eb + wt * 0.5 * p->GJ * dm * dm) / lb;
    }
}

bool cs_rod_param_gradient_add(const cs_rod *rod, const double *x, double *gp)
{
    for (int64_t j = 0; j < rod->ne; ++j) stretch_param_gradient(rod, x, j, gp);
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i) {
        csi_rod_stencil s;
        if (!walk_next(rod, x, i, &w, &s)) return false;
        vertex_param_gradient(rod, &s, i, gp);
    }
    return true;
}

/* Second derivative in the rest lengths alone: stretching ∂²E/∂l̄² = EA s² l²/l̄³ per edge; a vertex
 * energy E_v = c/ℓ̄ (c independent of l̄, ℓ̄ = (l̄^{i−1} + l̄^i)/2) has ∂²E_v/∂l̄^a∂l̄^b = E_v/(2ℓ̄²)
 * for all four pairs of its two edges. */
bool cs_rod_rest_length_hvp(const cs_rod *rod, const double *x, const double *dl, double *out)
{
    for (int64_t j = 0; j < rod->ne; ++j) {
        double e[3];
        edge_vector(rod, x, j, e);
        double l2 = v3_dot(e, e), lb = rest_len(rod)[j], s = section_scale(rod)[j];
        out[j] += stretch_stiffness(rod, j) * s * s * l2 / (lb * lb * lb) * dl[j];
    }
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i) {
        csi_rod_stencil st;
        if (!walk_next(rod, x, i, &w, &st)) return false;
        double g[8], lb;
        double ev = vertex_local(rod, &st, i, g, NULL);
        int64_t e[2];
        stencil_edges(rod, i, e);
        lb = 0.5 * (rest_len(rod)[e[0]] + rest_len(rod)[e[1]]);
        double c = ev / (2 * lb * lb) * (dl[e[0]] + dl[e[1]]);
        out[e[0]] += c, out[e[1]] += c;
    }
    return true;
}

/* ---------------------------------------------------------------------------------- */
/* Hessian-vector product in the rest parameters, (∂²E/∂p²) dp at fixed x and frames */

/* Stretching, E = ½ k s² (l − l̄)²/l̄ (k = EA): ∂²/∂l̄² = k s² l²/l̄³, ∂²/∂l̄∂s = k s (1 − l²/l̄²),
 * ∂²/∂s² = k (l/l̄ − 1)² l̄. */
static void stretch_param_hvp(const cs_rod *r, const double *x, int64_t j, const double *dp, double *out)
{
    double e[3];
    edge_vector(r, x, j, e);
    double l2 = v3_dot(e, e), lb = rest_len(r)[j], s = section_scale(r)[j], k = stretch_stiffness(r, j);
    double strain = sqrt(l2) / lb - 1.0, hll = k * s * s * l2 / (lb * lb * lb), hls = k * s * (1.0 - l2 / (lb * lb));
    double hss = k * strain * strain * lb;
    int64_t ps = param_scale(r, j);
    out[j] += hll * dp[j] + hls * dp[ps];
    out[ps] += hls * dp[j] + hss * dp[ps];
}

/* Vertex i, E_v = (½ Δκᵀ B Δκ + ½ GJ Δm²)/ℓ̄ with Δκ = κ − κ̄, Δm = m − m̄, B = ½ Σ_j s_j⁴ B_j,
 * GJ = ½ Σ_j s_j⁴ GJ_j, ℓ̄ = (l̄^{i−1} + l̄^i)/2. Writing c_j = ½ s_j⁴ (½ Δκᵀ B_j Δκ + ½ GJ_j Δm²)
 * (so E_v = Σ c_j / ℓ̄) and g_κ = B Δκ, g_m = GJ Δm, the second derivatives are:
 * κ̄κ̄: B/ℓ̄; m̄m̄: GJ/ℓ̄; κ̄l̄: g_κ/(2ℓ̄²); m̄l̄: g_m/(2ℓ̄²); l̄l̄: E_v/(2ℓ̄²) (all four pairs);
 * κ̄s_j: −2 s_j³ B_j Δκ/ℓ̄; m̄s_j: −2 s_j³ GJ_j Δm/ℓ̄; s_js_j: 12 c_j/(s_j² ℓ̄); l̄s_j: −2 c_j/(s_j ℓ̄²). */
static void vertex_param_hvp(const cs_rod *r, const csi_rod_stencil *st, int64_t i, const double *dp, double *out)
{
    double B[3], GJ, lb;
    csi_rod_vertex_stiffness(r, i, B, &GJ, &lb);
    const double *kbar = rest_kappa(r) + 2 * (i - 1), *sc = section_scale(r);
    double dk[2] = {st->kappa[0] - kbar[0], st->kappa[1] - kbar[1]}, dm = st->m - rest_twist(r)[i - 1];
    double gk[2] = {B[0] * dk[0] + B[1] * dk[1], B[1] * dk[0] + B[2] * dk[1]}, gm = GJ * dm;
    double ev = 0.5 * (gk[0] * dk[0] + gk[1] * dk[1]) + 0.5 * gm * dm, l2 = lb * lb; /* E_v ℓ̄ */
    int64_t pk = param_kappa(r, i), pm = param_twist(r, i), pl[2];
    stencil_edges(r, i, pl);
    double dK[2] = {dp[pk], dp[pk + 1]}, dM = dp[pm], dL = dp[pl[0]] + dp[pl[1]];
    double wb = (r->terms & CS_ROD_BEND) ? 1.0 : 0.0, wt = (r->terms & CS_ROD_TWIST) ? 1.0 : 0.0;
    /* κ̄, m̄ and l̄ rows */
    out[pk] += (B[0] * dK[0] + B[1] * dK[1]) / lb + gk[0] / (2 * l2) * dL;
    out[pk + 1] += (B[1] * dK[0] + B[2] * dK[1]) / lb + gk[1] / (2 * l2) * dL;
    out[pm] += GJ * dM / lb + gm / (2 * l2) * dL;
    double lrow = (gk[0] * dK[0] + gk[1] * dK[1] + gm * dM) / (2 * l2) + ev / (2 * l2 * lb) * dL;
    for (int j = 0; j < 2; ++j) {
        const cs_rod_edge_props *p = &r->props[pl[j]];
        double sj = sc[pl[j]], s3 = sj * sj * sj;
        double bk[2] = {wb * (p->B[0] * dk[0] + p->B[1] * dk[1]), wb * (p->B[1] * dk[0] + p->B[2] * dk[1])};
        double tm = wt * p->GJ * dm;
        double cj = 0.5 * sj * s3 * (0.5 * (bk[0] * dk[0] + bk[1] * dk[1]) + 0.5 * tm * dm);
        int64_t ps = param_scale(r, pl[j]);
        double dS = dp[ps];
        out[pk] -= 2 * s3 * bk[0] / lb * dS, out[pk + 1] -= 2 * s3 * bk[1] / lb * dS;
        out[pm] -= 2 * s3 * tm / lb * dS;
        lrow -= 2 * cj / (sj * l2) * dS;
        out[ps] += -2 * s3 * (bk[0] * dK[0] + bk[1] * dK[1] + tm * dM) / lb + 12 * cj / (sj * sj * lb) * dS -
                   2 * cj / (sj * l2) * dL;
    }
    out[pl[0]] += lrow, out[pl[1]] += lrow;
}

bool cs_rod_param_hvp(const cs_rod *rod, const double *x, const double *dp, double *out)
{
    for (int64_t j = 0; j < rod->ne; ++j) stretch_param_hvp(rod, x, j, dp, out);
    stencil_walk w;
    walk_start(rod, x, &w);
    for (int64_t i = 1; i <= rod->ni; ++i) {
        csi_rod_stencil s;
        if (!walk_next(rod, x, i, &w, &s)) return false;
        vertex_param_hvp(rod, &s, i, dp, out);
    }
    return true;
}

