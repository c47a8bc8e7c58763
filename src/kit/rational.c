/* Rationalized C-shells (thesis §5.6 "C-shells"; cshell/kit.h design note, docs/kit.md): curved
 * beams as straight elements joined at rigid corners, one corner between neighbouring joints. */
#include "cshell/kit.h"
#include "kit_internal.h"

#include <math.h>
#include <string.h>

cs_kit_rational_def cs_kit_rational_def_default(void)
{
    cs_kit_rational_def d;
    d.corner_stiffness = 1e3;
    d.newton = cs_newton_def_default();
    d.newton.max_iter = 200;
    return d;
}

/* Point k of segment s's rest polyline (the chord's ends when it has none). */
static void seg_point(const cs_linkage_def *def, int64_t s, int64_t k, double out[3])
{
    const cs_linkage_segment_def *sd = &def->segments[s];
    if (sd->npoints >= 2) {
        memcpy(out, sd->points + 3 * k, sizeof(double) * 3);
        return;
    }
    int64_t j = k == 0 ? sd->joint_start : sd->joint_end;
    const double *p = j >= 0 ? def->joint_positions + 3 * j : (k == 0 ? sd->free_start : sd->free_end);
    memcpy(out, p, sizeof(double) * 3);
}

static int64_t seg_npoints(const cs_linkage_def *def, int64_t s)
{
    return def->segments[s].npoints >= 2 ? def->segments[s].npoints : 2;
}

/* Unit xy tangent of segment s at its start (end = 0) or end (end = 1), in the rod's direction:
 * second-order one-sided differences where the polyline has three points. */
static void end_tangent(const cs_linkage_def *def, int64_t s, int end, double t[2])
{
    int64_t m = seg_npoints(def, s);
    double p0[3], p1[3], p2[3];
    int64_t i0 = end ? m - 1 : 0, i1 = end ? m - 2 : 1, i2 = end ? m - 3 : 2;
    seg_point(def, s, i0, p0), seg_point(def, s, i1, p1);
    double sign = end ? -1.0 : 1.0;
    for (int c = 0; c < 2; ++c) t[c] = sign * (p1[c] - p0[c]);
    if (m >= 3) {
        seg_point(def, s, i2, p2);
        for (int c = 0; c < 2; ++c) t[c] = sign * (-3 * p0[c] + 4 * p1[c] - p2[c]);
    }
    double n = hypot(t[0], t[1]);
    t[0] /= n, t[1] /= n;
}

/* The segment of s's rod through the start (end = 0) or end (end = 1) joint of s, or -1 (a free
 * end, or a rod's first or last joint). Around a closed rod (cshell/linkage.h: its last segment
 * ends at its first segment's start joint) the first and the last segments are neighbours. */
static int64_t rod_neighbour(const cs_linkage_def *def, int64_t s, int end)
{
    const cs_linkage_segment_def *sd = &def->segments[s];
    int64_t j = end ? sd->joint_end : sd->joint_start, o = end ? s + 1 : s - 1;
    if (j < 0) return -1;
    if (o < 0 || o >= def->nsegments || def->segments[o].rod != sd->rod) { /* s ends its rod's chain: wrap */
        int64_t k = s;
        while (k + (end ? -1 : 1) >= 0 && k + (end ? -1 : 1) < def->nsegments &&
               def->segments[k + (end ? -1 : 1)].rod == sd->rod)
            k += end ? -1 : 1;
        o = k; /* the other end of the chain */
        if (o == s) return -1;
    }
    return (end ? def->segments[o].joint_start : def->segments[o].joint_end) == j ? o : -1;
}

/* The rod's tangent at the start (end = 0) or end (end = 1) joint of segment s: averaged with the
 * neighbouring segment of the same rod through that joint. */
static void joint_tangent(const cs_linkage_def *def, int64_t s, int end, double t[2])
{
    end_tangent(def, s, end, t);
    int64_t o = rod_neighbour(def, s, end);
    if (o < 0) return;
    double u[2];
    end_tangent(def, o, !end, u);
    t[0] += u[0], t[1] += u[1];
    double n = hypot(t[0], t[1]);
    if (n > 0) t[0] /= n, t[1] /= n;
}

/* Arc length of segment s's polyline, and the point at arc length f · length. */
static void polyline_at(const cs_linkage_def *def, int64_t s, double f, double out[2])
{
    int64_t m = seg_npoints(def, s);
    double L = 0, a[3], b[3];
    seg_point(def, s, m - 1, a);
    out[0] = a[0], out[1] = a[1];
    for (int64_t k = 0; k + 1 < m; ++k) {
        seg_point(def, s, k, a), seg_point(def, s, k + 1, b);
        L += hypot(b[0] - a[0], b[1] - a[1]);
    }
    double target = f * L, acc = 0;
    for (int64_t k = 0; k + 1 < m; ++k) {
        seg_point(def, s, k, a), seg_point(def, s, k + 1, b);
        double l = hypot(b[0] - a[0], b[1] - a[1]);
        if (acc + l >= target || k + 2 == m) {
            double u = l > 0 ? fmin(1.0, fmax(0.0, (target - acc) / l)) : 0.0;
            out[0] = a[0] + u * (b[0] - a[0]), out[1] = a[1] + u * (b[1] - a[1]);
            return;
        }
        acc += l;
    }
}

static double cross2(const double a[2], const double b[2]) { return a[0] * b[1] - a[1] * b[0]; }

/* The corner of a joint-joint segment from a to b (tangents ta at a, tb at b, rod direction):
 * where the tangent lines meet ahead of both joints; false when they do not (design note). */
static bool tangent_corner(const double a[2], const double ta[2], const double b[2], const double tb[2],
                           double c[2])
{
    double d[2] = {b[0] - a[0], b[1] - a[1]}, chord = hypot(d[0], d[1]);
    double det = cross2(ta, tb);
    if (!(fabs(det) > 1e-3)) return false;
    double s = cross2(d, tb) / det, t = cross2(ta, d) / det;
    if (!(s > 0.05 * chord && t > 0.05 * chord && s < 2 * chord && t < 2 * chord)) return false;
    c[0] = a[0] + s * ta[0], c[1] = a[1] + s * ta[1];
    return true;
}

/* Where the tangent lines do not meet ahead of both joints (an inflection, nearly parallel
 * tangents): the point nearest to both lines and to the segment's mid-arc point m in the least-
 * squares sense, (N_a + N_b + I) c = N_a a + N_b b + m with N the projectors normal to the lines,
 * so that the kink the straight elements cannot follow is shared by both joints; on a straight
 * segment this is the mid-arc point itself. */
static void compromise_corner(const cs_linkage_def *def, int64_t s, const double a[2], const double ta[2],
                              const double b[2], const double tb[2], double c[2])
{
    double m[2], A[3] = {1, 0, 1}, rhs[2];
    polyline_at(def, s, 0.5, m);
    rhs[0] = m[0], rhs[1] = m[1];
    const double *pt[2] = {a, b}, *tt[2] = {ta, tb};
    for (int k = 0; k < 2; ++k) {
        double n[2] = {-tt[k][1], tt[k][0]}, d = n[0] * pt[k][0] + n[1] * pt[k][1];
        A[0] += n[0] * n[0], A[1] += n[0] * n[1], A[2] += n[1] * n[1];
        rhs[0] += n[0] * d, rhs[1] += n[1] * d;
    }
    double det = A[0] * A[2] - A[1] * A[1];
    c[0] = (A[2] * rhs[0] - A[1] * rhs[1]) / det, c[1] = (A[0] * rhs[1] - A[1] * rhs[0]) / det;
}

static void add_element(cs_kit_rational *r, cs_kit_kind kind, int64_t var, int64_t rod, int64_t joint, int64_t seg)
{
    r->el[r->nel++] = (cs_kit_element){kind, var, rod, joint, seg};
}

/* Elements and their variables (cshell/kit.h: linear elements per (rod, joint), then angles). */
static void build_elements(cs_kit_rational *r, const cs_linkage_def *def)
{
    int64_t nv = 0;
    for (int64_t s = 0; s < r->ns; ++s) {
        const cs_linkage_segment_def *sd = &def->segments[s];
        csi_kit_seg *g = &r->seg[s];
        g->var_in = g->var_out = g->var_angle = -1;
        g->ja = sd->joint_start, g->jb = sd->joint_end;
    }
    for (int64_t s = 0; s < r->ns; ++s) {
        const cs_linkage_segment_def *sd = &def->segments[s];
        csi_kit_seg *g = &r->seg[s];
        if (g->ja >= 0) {
            int64_t prev = rod_neighbour(def, s, 0);
            if (prev >= 0) {
                add_element(r, CS_KIT_LINEAR, nv, sd->rod, g->ja, -1);
                r->seg[prev].var_out = nv, g->var_in = nv + 1, nv += 2;
            } else {
                add_element(r, CS_KIT_END, nv, sd->rod, g->ja, -1);
                g->var_in = nv++;
            }
        }
        if (g->jb >= 0) {
            if (rod_neighbour(def, s, 1) < 0) {
                add_element(r, CS_KIT_END, nv, sd->rod, g->jb, -1);
                g->var_out = nv++;
            }
        }
    }
    for (int64_t s = 0; s < r->ns; ++s)
        if (r->seg[s].ja >= 0 && r->seg[s].jb >= 0) {
            add_element(r, CS_KIT_ANGULAR, nv, def->segments[s].rod, -1, s);
            r->seg[s].var_angle = nv++;
        }
    r->nv = nv;
}

static cs_status check_flat(const cs_linkage_def *def, cs_error *err)
{
    if (def->joint_normals)
        for (int64_t j = 0; j < def->njoints; ++j) {
            const double *n = def->joint_normals + 3 * j;
            if (!(fabs(n[0]) + fabs(n[1]) <= 1e-12 * fabs(n[2]) && n[2] > 0))
                return cs_error_set(err, CS_ERR_INVALID, "rationalization: joint %lld: the normal is not +z",
                                    (long long)j);
        }
    for (int64_t j = 0; j < def->njoints; ++j)
        if (def->joint_positions[3 * j + 2] != 0)
            return cs_error_set(err, CS_ERR_INVALID, "rationalization: joint %lld is off the plane z = 0",
                                (long long)j);
    for (int64_t s = 0; s < def->nsegments; ++s) {
        const cs_linkage_segment_def *sd = &def->segments[s];
        if (sd->joint_start < 0 && sd->joint_end < 0)
            return cs_error_set(err, CS_ERR_INVALID, "rationalization: segment %lld has no joint", (long long)s);
        for (int64_t k = 0; k < seg_npoints(def, s); ++k) {
            double p[3];
            seg_point(def, s, k, p);
            if (p[2] != 0)
                return cs_error_set(err, CS_ERR_INVALID, "rationalization: segment %lld leaves the plane z = 0",
                                    (long long)s);
        }
    }
    return CS_OK;
}

/* The initial layout: corners, piece lengths, angles, and the straight-piece polylines. */
static void initial_layout(cs_kit_rational *r, const cs_linkage_def *def, cs_linkage_segment_def *segs,
                           double *pts)
{
    for (int64_t s = 0; s < r->ns; ++s) {
        csi_kit_seg *g = &r->seg[s];
        cs_linkage_segment_def *sd = &segs[s];
        double *P = pts + 9 * s;
        memset(P, 0, sizeof(double) * 9);
        double a[3], b[3];
        seg_point(def, s, 0, a), seg_point(def, s, seg_npoints(def, s) - 1, b);
        if (g->ja >= 0 && g->jb >= 0) {
            double ta[2], tb[2], c[2] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])};
            joint_tangent(def, s, 0, ta), joint_tangent(def, s, 1, tb);
            if (!tangent_corner(a, ta, b, tb, c)) compromise_corner(def, s, a, ta, b, tb, c), r->fallbacks++;
            double L1 = hypot(c[0] - a[0], c[1] - a[1]), L2 = hypot(b[0] - c[0], b[1] - c[1]);
            double u[2] = {(c[0] - a[0]) / L1, (c[1] - a[1]) / L1}, v[2] = {(b[0] - c[0]) / L2, (b[1] - c[1]) / L2};
            r->q0[g->var_in] = L1, r->q0[g->var_out] = L2;
            r->q0[g->var_angle] = atan2(cross2(u, v), u[0] * v[0] + u[1] * v[1]);
            g->corner[0] = c[0], g->corner[1] = c[1], g->corner[2] = 0;
            csi_kit_rational_split(r, s, L1, L2);
            P[0] = a[0], P[1] = a[1], P[3] = c[0], P[4] = c[1], P[6] = b[0], P[7] = b[1];
            sd->npoints = 3;
        } else {
            /* A free end: the piece continues the element straight through its joint. */
            bool at_start = g->ja >= 0;
            double t[2], L = hypot(b[0] - a[0], b[1] - a[1]);
            joint_tangent(def, s, at_start ? 0 : 1, t);
            if (at_start) {
                r->q0[g->var_in] = L;
                P[0] = a[0], P[1] = a[1], P[3] = a[0] + L * t[0], P[4] = a[1] + L * t[1];
                sd->free_end[0] = P[3], sd->free_end[1] = P[4], sd->free_end[2] = 0;
            } else {
                r->q0[g->var_out] = L;
                P[0] = b[0] - L * t[0], P[1] = b[1] - L * t[1], P[3] = b[0], P[4] = b[1];
                sd->free_start[0] = P[0], sd->free_start[1] = P[1], sd->free_start[2] = 0;
            }
            sd->npoints = 2;
        }
        sd->points = P;
    }
}

/* Per-edge properties with the corner edges stiffened (design note). */
static void corner_props(const cs_kit_rational *r, const cs_linkage_def *def, int64_t s, cs_rod_edge_props *props)
{
    const cs_linkage_segment_def *sd = &def->segments[s];
    for (int64_t e = 0; e < r->N; ++e) props[e] = sd->edge_props ? sd->edge_props[e] : sd->props;
    if (r->seg[s].var_angle < 0) return;
    for (int64_t e = r->seg[s].n1; e <= r->seg[s].n1 + 1; ++e) {
        for (int k = 0; k < 3; ++k) props[e].B[k] *= r->def.corner_stiffness;
        props[e].GJ *= r->def.corner_stiffness;
    }
}

/* Unit direction from a to b (3D) and the distance (as hypot of the xy distance and dz, so that a
 * flat layout's pieces are those of the plane bit for bit). */
static double unit_dir(const double a[3], const double b[3], double t[3])
{
    double d = hypot(hypot(b[0] - a[0], b[1] - a[1]), b[2] - a[2]);
    for (int c = 0; c < 3; ++c) t[c] = (b[c] - a[c]) / d;
    return d;
}

/* Rest vertices of segment s at q̃ along its straight pieces (3 per vertex; the joint edges at the
 * joints, the corner on a vertex). */
static void segment_vertices(const cs_kit_rational *r, const double *qt, int64_t s, const cs_linkage_def *lay,
                             double *v)
{
    const csi_kit_seg *g = &r->seg[s];
    int64_t N = r->N;
    const double *P = lay->segments[s].points;
    if (g->var_angle >= 0) {
        const double *a = P, *c = P + 3, *b = P + 6;
        double L1 = qt[g->var_in], L2 = qt[g->var_out], u[3], w[3];
        unit_dir(a, c, u), unit_dir(c, b, w);
        int64_t n1 = g->n1, n2 = N - 2 - n1;
        double h1 = (L1 - 0.5 * g->len_a) / (double)n1, h2 = (L2 - 0.5 * g->len_b) / (double)n2;
        for (int64_t k = 0; k <= N; ++k) {
            double d;
            const double *o, *t;
            if (k <= n1 + 1) o = a, t = u, d = k == 0 ? -0.5 * g->len_a : 0.5 * g->len_a + (double)(k - 1) * h1;
            else o = c, t = w, d = k == N ? L2 + 0.5 * g->len_b : (double)(k - n1 - 1) * h2;
            for (int i = 0; i < 3; ++i) v[3 * k + i] = o[i] + d * t[i];
        }
        return;
    }
    const double *a = P, *b = P + 3;
    double t[3];
    unit_dir(a, b, t);
    bool at_start = g->ja >= 0;
    double L = qt[at_start ? g->var_in : g->var_out], je = at_start ? g->len_a : g->len_b;
    double h = (L - 0.5 * je) / (double)(N - 1);
    for (int64_t k = 0; k <= N; ++k) {
        double d = at_start ? (k == 0 ? -0.5 * je : 0.5 * je + (double)(k - 1) * h)
                            : (k == N ? L + 0.5 * je : (double)k * h);
        const double *o = at_start ? a : b;
        if (!at_start) d -= L;
        for (int i = 0; i < 3; ++i) v[3 * k + i] = o[i] + d * t[i];
    }
}

/* Put the linkage's free vertices on the rationalized layout (the first ncoords coordinates; the
 * others, e.g. the stacking offsets of a flat layout, as built). */
static cs_status place_state(cs_kit_rational *r, const cs_linkage_def *lay, cs_error *err)
{
    int64_t n = cs_linkage_nvars(r->lk), N = r->N;
    double *q = cs_malloc(sizeof(double) * (size_t)n), *v = cs_malloc(sizeof(double) * 3 * (size_t)(N + 1));
    cs_status st = CS_OK;
    if (!q || !v) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory rationalizing a design");
    if (st == CS_OK) {
        memcpy(q, cs_linkage_state(r->lk), sizeof(double) * (size_t)n);
        for (int64_t s = 0; s < r->ns; ++s) {
            cs_linkage_segment_info info;
            cs_linkage_segment(r->lk, s, &info);
            segment_vertices(r, r->q0, s, lay, v);
            int64_t k0 = r->seg[s].ja >= 0 ? 2 : 0, k1 = r->seg[s].jb >= 0 ? N - 2 : N;
            CS_ASSERT(3 * (k1 - k0 + 1) <= info.nvars);
            for (int64_t k = k0; k <= k1; ++k)
                for (int i = 0; i < r->ncoords; ++i) q[info.var_offset + 3 * (k - k0) + i] = v[3 * k + i];
        }
        st = cs_linkage_set_state(r->lk, q, err);
    }
    cs_free(q), cs_free(v);
    return st;
}

cs_kit_rational *csi_kit_rational_alloc(const cs_linkage_def *flat, const cs_kit_rational_def *def, int corner_axis,
                                        int ncoords, cs_error *err)
{
    CS_ASSERT(flat && def && (corner_axis == 0 || corner_axis == 1) && (ncoords == 2 || ncoords == 3));
    if (!(def->corner_stiffness >= 1) || !isfinite(def->corner_stiffness)) {
        cs_error_set(err, CS_ERR_INVALID, "rationalization: corner_stiffness must be a finite number >= 1");
        return NULL;
    }
    int64_t ns = flat->nsegments;
    cs_kit_rational *r = cs_calloc(1, sizeof *r);
    if (r) {
        r->def = *def, r->ns = ns, r->N = flat->edges_per_segment;
        r->corner_axis = corner_axis, r->ncoords = ncoords;
        r->seg = cs_calloc((size_t)(ns > 0 ? ns : 1), sizeof *r->seg);
        r->el = cs_calloc((size_t)(3 * ns + 1), sizeof *r->el);
        r->q0 = cs_calloc((size_t)(3 * ns + 1), sizeof(double));
    }
    if (!r || !r->seg || !r->el || !r->q0) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory rationalizing a design");
        cs_kit_rational_destroy(&r);
        return NULL;
    }
    build_elements(r, flat);
    return r;
}

void csi_kit_rational_split(cs_kit_rational *r, int64_t s, double L1, double L2)
{
    int64_t N = r->N, n1 = (int64_t)lround((double)(N - 2) * L1 / (L1 + L2));
    r->seg[s].n1 = n1 < 1 ? 1 : n1 > N - 3 ? N - 3 : n1;
}

cs_status csi_kit_rational_finish(cs_kit_rational *r, const cs_linkage_def *flat, cs_linkage_def *lay,
                                  cs_linkage_segment_def *segs, cs_error *err)
{
    int64_t ns = r->ns, N = r->N;
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)(N * (ns > 0 ? ns : 1)));
    if (!props) return cs_error_set(err, CS_ERR_NOMEM, "out of memory rationalizing a design");
    for (int64_t s = 0; s < ns; ++s) corner_props(r, flat, s, props + N * s), segs[s].edge_props = props + N * s;
    lay->segments = segs;
    cs_status st = CS_OK;
    r->lk = cs_linkage_create(lay, err);
    if (!r->lk) st = err ? err->status : CS_ERR_INVALID;
    if (st == CS_OK) {
        r->np = cs_linkage_nparams(r->lk);
        r->p_base = cs_malloc(sizeof(double) * (size_t)r->np);
        if (!r->p_base) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory rationalizing a design");
    }
    if (st == CS_OK) {
        cs_linkage_params_get(r->lk, r->p_base);
        for (int64_t s = 0; s < ns; ++s) {
            const double *l = r->p_base + cs_linkage_param_offset(r->lk, s);
            r->seg[s].len_a = r->seg[s].ja >= 0 ? l[0] : 0;
            r->seg[s].len_b = r->seg[s].jb >= 0 ? l[N - 1] : 0;
        }
        st = cs_kit_rational_set(r, r->q0, err);
    }
    if (st == CS_OK) st = place_state(r, lay, err);
    cs_free(props);
    return st;
}

cs_kit_rational *cs_kit_rational_create(const cs_linkage_def *flat, const cs_kit_rational_def *def, cs_error *err)
{
    CS_ASSERT(flat && def);
    if (!flat->average_angle) {
        cs_error_set(err, CS_ERR_INVALID, "rationalization: the linkage must use average-angle variables");
        return NULL;
    }
    if (check_flat(flat, err) != CS_OK) return NULL;
    cs_kit_rational *r = csi_kit_rational_alloc(flat, def, 0, 2, err);
    if (!r) return NULL;
    int64_t ns = flat->nsegments;
    cs_linkage_segment_def *segs = cs_malloc(sizeof *segs * (size_t)(ns > 0 ? ns : 1));
    double *pts = cs_malloc(sizeof(double) * 9 * (size_t)(ns > 0 ? ns : 1));
    cs_status st = CS_OK;
    if (!segs || !pts) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory rationalizing a design");
    cs_linkage_def lay = *flat;
    if (st == CS_OK) {
        memcpy(segs, flat->segments, sizeof *segs * (size_t)ns);
        initial_layout(r, flat, segs, pts);
        st = csi_kit_rational_finish(r, flat, &lay, segs, err);
    }
    cs_free(segs), cs_free(pts);
    if (st != CS_OK) cs_kit_rational_destroy(&r);
    return r;
}

void cs_kit_rational_destroy(cs_kit_rational **r)
{
    if (!r || !*r) return;
    cs_linkage_destroy(&(*r)->lk);
    cs_free((*r)->seg), cs_free((*r)->el), cs_free((*r)->q0), cs_free((*r)->p_base);
    cs_free(*r);
    *r = NULL;
}

int64_t cs_kit_rational_nvars(const cs_kit_rational *r) { return r->nv; }
const double *cs_kit_rational_q0(const cs_kit_rational *r) { return r->q0; }
int64_t cs_kit_rational_nelements(const cs_kit_rational *r) { return r->nel; }
const cs_kit_element *cs_kit_rational_elements(const cs_kit_rational *r) { return r->el; }
int64_t cs_kit_rational_fallbacks(const cs_kit_rational *r) { return r->fallbacks; }
cs_linkage *cs_kit_rational_linkage(cs_kit_rational *r) { return r->lk; }

bool cs_kit_rational_corner(const cs_kit_rational *r, int64_t seg, double xy[2])
{
    CS_ASSERT(seg >= 0 && seg < r->ns);
    if (r->seg[seg].var_angle < 0) return false;
    xy[0] = r->seg[seg].corner[0], xy[1] = r->seg[seg].corner[1];
    return true;
}

/* Rest lengths of the inner edges of segment s: (first inner edge, count, length) per piece. */
typedef struct piece {
    int64_t e0, n, var;
    double joint_edge;
} piece;

static int segment_pieces(const cs_kit_rational *r, int64_t s, piece pc[2])
{
    const csi_kit_seg *g = &r->seg[s];
    int64_t N = r->N;
    if (g->var_angle >= 0) {
        pc[0] = (piece){1, g->n1, g->var_in, g->len_a};
        pc[1] = (piece){g->n1 + 1, N - 2 - g->n1, g->var_out, g->len_b};
        return 2;
    }
    if (g->ja >= 0) pc[0] = (piece){1, N - 1, g->var_in, g->len_a};
    else pc[0] = (piece){0, N - 1, g->var_out, g->len_b};
    return 1;
}

cs_status cs_kit_rational_rest_params(const cs_kit_rational *r, const double *qt, double *p, cs_error *err)
{
    CS_ASSERT(r && qt && p);
    int64_t N = r->N;
    for (int64_t i = 0; i < r->nel; ++i) {
        const cs_kit_element *e = &r->el[i];
        for (int k = 0; k < cs_kit_kind_size(e->kind); ++k)
            if (!isfinite(qt[e->var + k]))
                return cs_error_set(err, CS_ERR_INVALID, "kit element %lld: parameter %d is not finite",
                                    (long long)i, k);
        if (e->kind == CS_KIT_ANGULAR && !(fabs(qt[e->var]) < CS_PI))
            return cs_error_set(err, CS_ERR_INVALID, "kit element %lld: corner angle %.17g rad outside (-pi, pi)",
                                (long long)i, qt[e->var]);
    }
    memcpy(p, r->p_base, sizeof(double) * (size_t)r->np);
    for (int64_t s = 0; s < r->ns; ++s) {
        double *l = p + cs_linkage_param_offset(r->lk, s), *kap = l + N;
        piece pc[2];
        int npc = segment_pieces(r, s, pc);
        for (int k = 0; k < npc; ++k) {
            double L = qt[pc[k].var] - 0.5 * pc[k].joint_edge;
            if (!(L > 0))
                return cs_error_set(err, CS_ERR_INVALID,
                                    "kit: segment %lld: a piece of %.17g m is not longer than half its joint edge",
                                    (long long)s, qt[pc[k].var]);
            for (int64_t e = pc[k].e0; e < pc[k].e0 + pc[k].n; ++e) l[e] = L / (double)pc[k].n;
        }
        for (int64_t i = 0; i < 2 * (N - 1); ++i) kap[i] = 0;
        if (r->seg[s].var_angle >= 0) kap[2 * r->seg[s].n1 + r->corner_axis] = 2 * tan(0.5 * qt[r->seg[s].var_angle]);
    }
    return CS_OK;
}

void cs_kit_rational_rest_vjp(const cs_kit_rational *r, const double *qt, const double *w, double *gq)
{
    CS_ASSERT(r && qt && w && gq);
    int64_t N = r->N;
    memset(gq, 0, sizeof(double) * (size_t)r->nv);
    for (int64_t s = 0; s < r->ns; ++s) {
        const double *wl = w + cs_linkage_param_offset(r->lk, s);
        piece pc[2];
        int npc = segment_pieces(r, s, pc);
        for (int k = 0; k < npc; ++k)
            for (int64_t e = pc[k].e0; e < pc[k].e0 + pc[k].n; ++e) gq[pc[k].var] += wl[e] / (double)pc[k].n;
        int64_t va = r->seg[s].var_angle;
        if (va >= 0) {
            double t = tan(0.5 * qt[va]);
            gq[va] += wl[N + 2 * r->seg[s].n1 + r->corner_axis] * (1 + t * t);
        }
    }
}

cs_status cs_kit_rational_set(cs_kit_rational *r, const double *qt, cs_error *err)
{
    double *p = cs_malloc(sizeof(double) * (size_t)r->np);
    if (!p) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = cs_kit_rational_rest_params(r, qt, p, err);
    if (st == CS_OK) st = cs_linkage_params_set(r->lk, p, err);
    cs_free(p);
    return st;
}

cs_newton_def csi_kit_rational_newton_def(const cs_kit_rational *r)
{
    /* An assembly that is already at rest has a gradient of round-off: an absolute tolerance on the
     * force scale Y V0 / Σ l̄ (N) stops there instead of chasing a relative decrease. */
    double total = 0;
    for (int64_t sg = 0; sg < r->ns; ++sg)
        for (int64_t e = 0; e < r->N; ++e) total += r->p_base[cs_linkage_param_offset(r->lk, sg) + e];
    cs_newton_def nd = r->def.newton;
    nd.gtol_abs = fmax(nd.gtol_abs, 1e-11 * cs_linkage_stiffness_volume(r->lk) / total);
    return nd;
}

double csi_kit_rational_min_length(const cs_kit_rational *r)
{
    double m = 0;
    for (int64_t s = 0; s < r->ns; ++s) m = fmax(m, 0.5 * fmax(r->seg[s].len_a, r->seg[s].len_b));
    return m;
}

cs_status cs_kit_rational_rest_solve(cs_kit_rational *r, cs_newton_report *rep, cs_error *err)
{
    int64_t n = cs_linkage_nvars(r->lk);
    cs_newton_def nd = csi_kit_rational_newton_def(r);
    cs_model m = cs_linkage_model(r->lk);
    cs_newton *nw = cs_newton_create(&m, cs_linkage_fixed(r->lk), &nd, err);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    cs_newton_report local;
    if (!rep) rep = &local;
    memset(rep, 0, sizeof *rep);
    cs_status st = CS_OK;
    if (!nw || !q) st = nw ? cs_error_set(err, CS_ERR_NOMEM, "out of memory") : (err ? err->status : CS_ERR_INVALID);
    if (st == CS_OK) {
        memcpy(q, cs_linkage_state(r->lk), sizeof(double) * (size_t)n);
        st = cs_newton_solve(nw, q, rep, err);
        if (st >= CS_OK) {
            cs_status s2 = cs_linkage_set_state(r->lk, q, err);
            if (s2 != CS_OK) st = s2;
        }
    }
    cs_newton_destroy(&nw);
    cs_free(q);
    return st;
}

double cs_kit_rational_corner_angle(cs_kit_rational *r, int64_t seg)
{
    CS_ASSERT(seg >= 0 && seg < r->ns);
    if (r->seg[seg].var_angle < 0) return NAN;
    const cs_rod *rod = cs_linkage_segment_rod(r->lk, seg);
    double *x = cs_malloc(sizeof(double) * (size_t)cs_rod_nvars(rod));
    if (!x) return NAN;
    double out = NAN;
    if (cs_linkage_rod_state(r->lk, cs_linkage_state(r->lk), seg, x)) {
        int64_t k = r->seg[seg].n1 + 1;
        double e0[3], e1[3], c[3];
        for (int i = 0; i < 3; ++i) e0[i] = x[3 * k + i] - x[3 * (k - 1) + i], e1[i] = x[3 * (k + 1) + i] - x[3 * k + i];
        c[0] = e0[1] * e1[2] - e0[2] * e1[1], c[1] = e0[2] * e1[0] - e0[0] * e1[2], c[2] = e0[0] * e1[1] - e0[1] * e1[0];
        out = atan2(sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), e0[0] * e1[0] + e0[1] * e1[1] + e0[2] * e1[2]);
    }
    cs_free(x);
    return out;
}
