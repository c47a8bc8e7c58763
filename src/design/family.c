/* cshell — layouts and their topology families (thesis §4.6): rectangular and rhombic lattices,
 * annuli in polar coordinates, rings of copied curves. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "design/planar_map.h"

void cs_layout_free(cs_layout *L)
{
    if (!L) return;
    cs_free(L->xy), cs_free(L->curve_start), cs_free(L->curve_nodes), cs_free(L->family), cs_free(L->offsets);
    cs_free(L->tris), cs_free(L->curves);
    memset(L, 0, sizeof *L);
}

bool csi_layout_alloc(cs_layout *L, int64_t nnodes, int64_t ncurves, int64_t ncurve_nodes, int64_t k,
                     int64_t ntris)
{
    memset(L, 0, sizeof *L);
    L->nnodes = nnodes, L->ncurves = ncurves, L->control_points = k, L->ntris = ntris;
    int64_t nseg = ncurve_nodes - ncurves;
    L->xy = cs_calloc((size_t)(2 * nnodes) + 1, sizeof(double));
    L->curve_start = cs_calloc((size_t)ncurves + 1, sizeof(int64_t));
    L->curve_nodes = cs_calloc((size_t)ncurve_nodes + 1, sizeof(int64_t));
    L->family = cs_calloc((size_t)ncurves + 1, sizeof(int));
    L->offsets = cs_calloc((size_t)(k * (nseg > 0 ? nseg : 0)) + 1, sizeof(double));
    L->tris = cs_calloc((size_t)(3 * ntris) + 1, sizeof(int64_t));
    L->curves = cs_calloc((size_t)ncurves + 1, sizeof(cs_design_curve));
    if (!L->xy || !L->curve_start || !L->curve_nodes || !L->family || !L->offsets || !L->tris || !L->curves) {
        cs_layout_free(L);
        return false;
    }
    return true;
}

bool csi_layout_curve_closed(const cs_layout *L, int64_t c)
{
    int64_t i0 = L->curve_start[c], i1 = L->curve_start[c + 1];
    return i1 - i0 >= 4 && L->curve_nodes[i0] == L->curve_nodes[i1 - 1];
}

void csi_layout_finish(cs_layout *L)
{
    for (int64_t c = 0; c < L->ncurves; ++c) {
        bool closed = csi_layout_curve_closed(L, c); /* its first node repeated at the end */
        L->curves[c].nnodes = L->curve_start[c + 1] - L->curve_start[c] - (closed ? 1 : 0);
        L->curves[c].nodes = L->curve_nodes + L->curve_start[c];
        L->curves[c].closed = closed;
    }
}

int64_t cs_layout_nsegments(const cs_layout *L)
{
    return L->curve_start[L->ncurves] - L->ncurves;
}

cs_design_def cs_layout_design_def(const cs_layout *L, const cs_design_def *base)
{
    cs_design_def d = base ? *base : cs_design_def_default();
    d.nnodes = L->nnodes, d.ncurves = L->ncurves, d.curves = L->curves, d.control_points = L->control_points;
    return d;
}

void cs_layout_q(const cs_layout *L, double *q)
{
    memcpy(q, L->xy, sizeof(double) * 2 * (size_t)L->nnodes);
    memcpy(q + 2 * L->nnodes, L->offsets, sizeof(double) * (size_t)(L->control_points * cs_layout_nsegments(L)));
}

cs_status cs_layout_copy(const cs_layout *s, cs_layout *d, cs_error *err)
{
    if (!s || !d) return cs_error_set(err, CS_ERR_INVALID, "layout: NULL argument");
    if (!csi_layout_alloc(d, s->nnodes, s->ncurves, s->curve_start[s->ncurves], s->control_points, s->ntris))
        return cs_error_set(err, CS_ERR_NOMEM, "layout: out of memory");
    memcpy(d->xy, s->xy, sizeof(double) * 2 * (size_t)s->nnodes);
    memcpy(d->curve_start, s->curve_start, sizeof(int64_t) * (size_t)(s->ncurves + 1));
    memcpy(d->curve_nodes, s->curve_nodes, sizeof(int64_t) * (size_t)s->curve_start[s->ncurves]);
    memcpy(d->family, s->family, sizeof(int) * (size_t)s->ncurves);
    memcpy(d->offsets, s->offsets, sizeof(double) * (size_t)(s->control_points * cs_layout_nsegments(s)));
    memcpy(d->tris, s->tris, sizeof(int64_t) * 3 * (size_t)s->ntris);
    csi_layout_finish(d);
    return CS_OK;
}

void csi_layout_fit_offsets(int64_t npts, const double *p, int64_t k, double *off)
{
    const double *a = p, *b = p + 2 * (npts - 1);
    double e[2] = {b[0] - a[0], b[1] - a[1]}, len2 = e[0] * e[0] + e[1] * e[1], len = sqrt(len2);
    for (int64_t i = 1; i <= k; ++i) {
        double f = (double)i / (double)(k + 1), val = 0;
        double tprev = 0;
        for (int64_t j = 1; j < npts; ++j) {
            const double *x = p + 2 * j, *y = p + 2 * (j - 1);
            double t = ((x[0] - a[0]) * e[0] + (x[1] - a[1]) * e[1]) / len2;
            if (t >= f || j == npts - 1) { /* linear interpolation inside the crossing edge */
                double w = t > tprev ? (f - tprev) / (t - tprev) : 1.0;
                w = w < 0 ? 0 : (w > 1 ? 1 : w);
                double px = y[0] + w * (x[0] - y[0]) - a[0], py = y[1] + w * (x[1] - y[1]) - a[1];
                val = (e[0] * py - e[1] * px) / len; /* left normal ẑ × e / |e| */
                break;
            }
            tprev = t;
        }
        off[i - 1] = val;
    }
}

/* The total-size bound of cshell/design_family.h, for a family whose parameters (described by
 * what, e.g. "6 x 6 grid points") give nodes nodes and segments segments. */
static cs_status check_size(const char *family, const char *what, int64_t nodes, int64_t segments, cs_error *err)
{
    if (nodes <= CS_LAYOUT_MAX_NODES && segments <= CS_LAYOUT_MAX_SEGMENTS) return CS_OK;
    return cs_error_set(err, CS_ERR_INVALID, "%s: %s give %lld nodes and %lld segments; a layout has at most %d nodes "
                        "and %d segments", family, what, (long long)nodes, (long long)segments, CS_LAYOUT_MAX_NODES,
                        CS_LAYOUT_MAX_SEGMENTS);
}

/* ---------------------------------------------------------------------------------- */

cs_lattice_def cs_lattice_def_default(void)
{
    cs_lattice_def d = {6, 6, 1.0, 1.0, 0.0, {0, 0}, false, 1};
    return d;
}

cs_status cs_layout_lattice(const cs_lattice_def *def, cs_layout *out, cs_error *err)
{
    if (!def || !out) return cs_error_set(err, CS_ERR_INVALID, "lattice: NULL argument");
    memset(out, 0, sizeof *out);
    const int64_t nx = def->nx, ny = def->ny;
    if (nx < 2 || ny < 2 || nx > 100000 || ny > 100000 || def->control_points < 0)
        return cs_error_set(err, CS_ERR_INVALID, "lattice: needs nx, ny >= 2 and k >= 0");
    double vals[5] = {def->dx, def->dy, def->rotation, def->origin[0], def->origin[1]};
    if (!cs_all_finite(vals, 5) || !(def->dx > 0) || !(def->dy > 0))
        return cs_error_set(err, CS_ERR_INVALID, "lattice: spacings must be finite and > 0");
    char what[64];
    snprintf(what, sizeof what, "%lld x %lld grid points", (long long)nx, (long long)ny);
    /* rectangular: every point, rows and columns; rhombic: the points with i + j even, one
     * diagonal per cell */
    cs_status size = def->rhombic ? check_size("lattice", what, (nx * ny + 1) / 2, (nx - 1) * (ny - 1), err)
                                  : check_size("lattice", what, nx * ny, ny * (nx - 1) + nx * (ny - 1), err);
    if (size != CS_OK) return size;
    int64_t *id = cs_malloc(sizeof(int64_t) * (size_t)(nx * ny));
    if (!id) return cs_error_set(err, CS_ERR_NOMEM, "lattice: out of memory");
    int64_t nn = 0;
    for (int64_t j = 0; j < ny; ++j)
        for (int64_t i = 0; i < nx; ++i) id[j * nx + i] = (!def->rhombic || (i + j) % 2 == 0) ? nn++ : -1;
#define ID(i, j) ((i) >= 0 && (i) < nx && (j) >= 0 && (j) < ny ? id[(j) * nx + (i)] : -1)
    /* curves: count first */
    int64_t ncurves = 0, ncn = 0, ntris = 0;
    for (int pass = 0; pass < 2; ++pass) {
        int64_t c = 0, p = 0, t = 0;
        if (!def->rhombic) {
            for (int64_t j = 0; j < ny; ++j, ++c) {
                if (pass) out->curve_start[c] = p, out->family[c] = 0;
                for (int64_t i = 0; i < nx; ++i, ++p)
                    if (pass) out->curve_nodes[p] = ID(i, j);
            }
            for (int64_t i = 0; i < nx; ++i, ++c) {
                if (pass) out->curve_start[c] = p, out->family[c] = 1;
                for (int64_t j = 0; j < ny; ++j, ++p)
                    if (pass) out->curve_nodes[p] = ID(i, j);
            }
            for (int64_t j = 0; j + 1 < ny; ++j)
                for (int64_t i = 0; i + 1 < nx; ++i, t += 2)
                    if (pass) {
                        int64_t a = ID(i, j), b = ID(i + 1, j), cc = ID(i + 1, j + 1), d = ID(i, j + 1);
                        /* the corner cells at (nx-1, 0) and (0, ny-1) split through their
                         * corner node, so that no triangle has three boundary vertices (a harmonic
                         * map onto a polygon would flatten it, Floater 2003) */
                        bool flip = (i + 2 == nx && j == 0) || (i == 0 && j + 2 == ny);
                        int64_t tt[6] = {a, b, cc, a, cc, d}, tf[6] = {a, b, d, b, cc, d};
                        if (flip) memcpy(tt, tf, sizeof tt);
                        memcpy(out->tris + 3 * t, tt, sizeof tt);
                    }
        } else {
            for (int fam = 0; fam < 2; ++fam) {
                int64_t dj = fam == 0 ? 1 : -1;
                /* starts: points whose predecessor (i-1, j-dj) is outside the grid */
                for (int64_t s = 0; s < nx + ny; ++s) {
                    int64_t i0, j0;
                    if (s < ny) i0 = 0, j0 = fam == 0 ? ny - 1 - s : s;
                    else i0 = s - ny + 1, j0 = fam == 0 ? 0 : ny - 1;
                    if (i0 >= nx || ID(i0, j0) < 0) continue;
                    int64_t len = 0;
                    while (ID(i0 + len, j0 + dj * len) >= 0) ++len;
                    if (len < 2) continue;
                    if (pass) {
                        out->curve_start[c] = p, out->family[c] = fam;
                        for (int64_t m = 0; m < len; ++m) out->curve_nodes[p + m] = ID(i0 + m, j0 + dj * m);
                    }
                    ++c, p += len;
                }
            }
            for (int64_t j = 0; j < ny; ++j)
                for (int64_t i = 0; i < nx; ++i) {
                    if ((i + j) % 2 == 0) continue;
                    int64_t nb[4] = {ID(i + 1, j), ID(i, j + 1), ID(i - 1, j), ID(i, j - 1)}, got[4], ng = 0;
                    for (int q = 0; q < 4; ++q)
                        if (nb[q] >= 0) got[ng++] = nb[q];
                    if (ng == 4) {
                        if (pass) {
                            int64_t tt[6] = {got[0], got[1], got[2], got[0], got[2], got[3]};
                            memcpy(out->tris + 3 * t, tt, sizeof tt);
                        }
                        t += 2;
                    } else if (ng == 3) {
                        if (pass) memcpy(out->tris + 3 * t, got, sizeof(int64_t) * 3);
                        t += 1;
                    }
                }
        }
        if (!pass) {
            ncurves = c, ncn = p, ntris = t;
            if (!csi_layout_alloc(out, nn, ncurves, ncn, def->control_points, ntris)) {
                cs_free(id);
                return cs_error_set(err, CS_ERR_NOMEM, "lattice: out of memory");
            }
        } else {
            out->curve_start[c] = p;
        }
    }
    double cr = cos(def->rotation), sr = sin(def->rotation);
    for (int64_t j = 0; j < ny; ++j)
        for (int64_t i = 0; i < nx; ++i) {
            int64_t v = ID(i, j);
            if (v < 0) continue;
            double x = (double)i * def->dx, y = (double)j * def->dy;
            out->xy[2 * v] = def->origin[0] + cr * x - sr * y, out->xy[2 * v + 1] = def->origin[1] + sr * x + cr * y;
        }
#undef ID
    cs_free(id);
    csi_layout_finish(out);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Offsets of segment seg along a parametric curve P(t), t ∈ [0, 1] (P(0), P(1) its nodes). */
typedef void (*curve_fn)(const void *ctx, double t, double p[2]);
enum { FIT_SAMPLES = 65 };

static void fit_segment(cs_layout *L, int64_t seg, curve_fn f, const void *ctx)
{
    double pts[2 * FIT_SAMPLES];
    for (int j = 0; j < FIT_SAMPLES; ++j) f(ctx, (double)j / (FIT_SAMPLES - 1), pts + 2 * j);
    csi_layout_fit_offsets(FIT_SAMPLES, pts, L->control_points, L->offsets + seg * L->control_points);
}

typedef struct polar_seg {
    double th0, th1, r0, r1;
} polar_seg;
static void polar_curve(const void *ctx, double t, double p[2])
{
    const polar_seg *s = ctx;
    double th = s->th0 + t * (s->th1 - s->th0), r = s->r0 + t * (s->r1 - s->r0);
    p[0] = r * cos(th), p[1] = r * sin(th);
}

cs_annulus_def cs_annulus_def_default(void)
{
    cs_annulus_def d = {12, 4, 1.0, 2.0, false, 0.25, 1, false};
    return d;
}

cs_status cs_layout_annulus(const cs_annulus_def *def, cs_layout *out, cs_error *err)
{
    if (!def || !out) return cs_error_set(err, CS_ERR_INVALID, "annulus: NULL argument");
    memset(out, 0, sizeof *out);
    const int64_t M = def->nangular, R = def->nrings;
    if (M < 3 || R < 2 || M > 1000000 || R > 1000000 || def->control_points < 0 || (def->rhombic && M % 2))
        return cs_error_set(err, CS_ERR_INVALID, "annulus: needs nangular >= 3 (even when rhombic), nrings >= 2, k >= 0");
    if (!isfinite(def->r_inner) || !isfinite(def->r_outer) || !(def->r_inner > 0) || !(def->r_outer > def->r_inner))
        return cs_error_set(err, CS_ERR_INVALID, "annulus: needs 0 < r_inner < r_outer");
    if (!def->rhombic && !(def->seam_stub >= 0 && def->seam_stub < 0.5))
        return cs_error_set(err, CS_ERR_INVALID, "annulus: seam_stub must lie in [0, 0.5)");
    if (def->rhombic && def->closed)
        return cs_error_set(err, CS_ERR_INVALID, "annulus: closed rings need the non-rhombic annulus (its spirals have ends)");
    char what[64];
    snprintf(what, sizeof what, "%lld joints on each of %lld rings", (long long)M, (long long)R);
    /* closed rings (M segments) or rings cut at the seam (M - 1 segments, M + 1 with the two stubs)
     * and radial curves; spirals: M / 2 joints per ring, M curves of R - 1 segments */
    const int64_t stubs = !def->closed && def->seam_stub > 0 ? 2 : 0, ring_segs = def->closed ? M : M - 1 + stubs;
    cs_status size = def->rhombic ? check_size("annulus", what, M / 2 * R, M * (R - 1), err)
                                  : check_size("annulus", what, M * R + stubs * R, R * ring_segs + M * (R - 1), err);
    if (size != CS_OK) return size;
    const double dth = 2 * CS_PI / (double)M, dr = (def->r_outer - def->r_inner) / (double)(R - 1);
    const int64_t k = def->control_points;
    if (!def->rhombic) {
        bool stub = stubs > 0;
        int64_t nj = M * R, nn = nj + (stub ? 2 * R : 0), ncn = R * (ring_segs + 1) + M * R;
        if (!csi_layout_alloc(out, nn, R + M, ncn, k, 0)) return cs_error_set(err, CS_ERR_NOMEM, "annulus: out of memory");
        for (int64_t i = 0; i < R; ++i)
            for (int64_t m = 0; m < M; ++m) {
                double r = def->r_inner + (double)i * dr, th = (double)m * dth;
                out->xy[2 * (i * M + m)] = r * cos(th), out->xy[2 * (i * M + m) + 1] = r * sin(th);
            }
        int64_t p = 0, seg = 0;
        for (int64_t i = 0; i < R; ++i) { /* ring i, closed (its first node again at the end) or cut at the seam */
            double r = def->r_inner + (double)i * dr;
            out->curve_start[i] = p, out->family[i] = 0;
            double th_first = 0, th_last = (double)(M - 1) * dth;
            if (stub) {
                int64_t s0 = nj + 2 * i, s1 = nj + 2 * i + 1;
                double a0 = -def->seam_stub * dth, a1 = th_last + def->seam_stub * dth;
                out->xy[2 * s0] = r * cos(a0), out->xy[2 * s0 + 1] = r * sin(a0);
                out->xy[2 * s1] = r * cos(a1), out->xy[2 * s1 + 1] = r * sin(a1);
                out->curve_nodes[p++] = s0;
                polar_seg ps = {a0, th_first, r, r};
                fit_segment(out, seg++, polar_curve, &ps);
            }
            for (int64_t m = 0; m < M; ++m) {
                out->curve_nodes[p++] = i * M + m;
                if (m + 1 < M || def->closed) {
                    polar_seg ps = {(double)m * dth, (double)(m + 1) * dth, r, r};
                    fit_segment(out, seg++, polar_curve, &ps);
                }
            }
            if (def->closed) out->curve_nodes[p++] = i * M;
            if (stub) {
                out->curve_nodes[p++] = nj + 2 * i + 1;
                polar_seg ps = {th_last, th_last + def->seam_stub * dth, r, r};
                fit_segment(out, seg++, polar_curve, &ps);
            }
        }
        for (int64_t m = 0; m < M; ++m) { /* radial curves: straight */
            out->curve_start[R + m] = p, out->family[R + m] = 1;
            for (int64_t i = 0; i < R; ++i) out->curve_nodes[p++] = i * M + m;
            seg += R - 1;
        }
        out->curve_start[R + M] = p;
    } else {
        const int64_t H = M / 2;
        if (!csi_layout_alloc(out, H * R, M, M * R, k, 0)) return cs_error_set(err, CS_ERR_NOMEM, "annulus: out of memory");
        for (int64_t i = 0; i < R; ++i)
            for (int64_t m = i % 2; m < M; m += 2) {
                double r = def->r_inner + (double)i * dr, th = (double)m * dth;
                out->xy[2 * (i * H + m / 2)] = r * cos(th), out->xy[2 * (i * H + m / 2) + 1] = r * sin(th);
            }
        int64_t p = 0, seg = 0, c = 0;
        for (int fam = 0; fam < 2; ++fam)
            for (int64_t m0 = 0; m0 < M; m0 += 2, ++c) {
                out->curve_start[c] = p, out->family[c] = fam;
                for (int64_t i = 0; i < R; ++i) {
                    int64_t mu = fam == 0 ? m0 + i : m0 - i, m = ((mu % M) + M) % M;
                    out->curve_nodes[p++] = i * H + m / 2;
                    if (i + 1 < R) {
                        int64_t mv = fam == 0 ? mu + 1 : mu - 1;
                        polar_seg ps = {(double)mu * dth, (double)mv * dth, def->r_inner + (double)i * dr,
                                        def->r_inner + (double)(i + 1) * dr};
                        fit_segment(out, seg++, polar_curve, &ps);
                    }
                }
            }
        out->curve_start[c] = p;
    }
    csi_layout_finish(out);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */

cs_ring_def cs_ring_def_default(void)
{
    cs_ring_def d = {8, 1.0, 3.0, NULL, NULL, CS_PI / 2, 1};
    return d;
}

typedef struct ring_ctx {
    const cs_ring_def *def;
    double th0, base, sign, s0, s1;
} ring_ctx;
static double ring_theta(const cs_ring_def *def, double s)
{
    return def->theta ? def->theta(s, def->ctx) : def->twist * s;
}
static void ring_curve(const void *ctx, double t, double p[2])
{
    const ring_ctx *c = ctx;
    double s = c->s0 + t * (c->s1 - c->s0);
    double th = c->base + c->sign * (ring_theta(c->def, s) - c->th0);
    double r = c->def->r_inner + s * (c->def->r_outer - c->def->r_inner);
    p[0] = r * cos(th), p[1] = r * sin(th);
}

cs_status cs_layout_ring(const cs_ring_def *def, cs_layout *out, cs_error *err)
{
    if (!def || !out) return cs_error_set(err, CS_ERR_INVALID, "ring: NULL argument");
    memset(out, 0, sizeof *out);
    const int64_t n = def->ncopies, k = def->control_points;
    if (n < 2 || n > 100000 || k < 0) return cs_error_set(err, CS_ERR_INVALID, "ring: needs ncopies >= 2, k >= 0");
    if (!isfinite(def->r_inner) || !isfinite(def->r_outer) || !(def->r_inner >= 0) || !(def->r_outer > def->r_inner))
        return cs_error_set(err, CS_ERR_INVALID, "ring: needs 0 <= r_inner < r_outer");
    /* θ strictly increasing (checked on a fine sampling) */
    const double th0 = ring_theta(def, 0), th1 = ring_theta(def, 1);
    double prev = th0;
    for (int j = 1; j <= 512; ++j) {
        double t = ring_theta(def, j / 512.0);
        if (!isfinite(t) || !(t > prev)) return cs_error_set(err, CS_ERR_INVALID, "ring: θ(s) must be finite and strictly increasing");
        prev = t;
    }
    int64_t Mx = (int64_t)floor((double)n * (th1 - th0) / CS_PI + 1e-12);
    if (Mx < 1 || Mx > 100000)
        return cs_error_set(err, CS_ERR_INVALID, "ring: the curve turns by %g deg; needs at least 180/ncopies deg",
                            (th1 - th0) / CS_DEG);
    int64_t J = Mx + 1; /* joints per curve */
    char what[64];
    snprintf(what, sizeof what, "%lld copies crossing %lld times", (long long)n, (long long)J);
    cs_status size = check_size("ring", what, J * n, 2 * n * (J - 1), err);
    if (size != CS_OK) return size;
    double *s = cs_malloc(sizeof(double) * (size_t)J);
    if (!s) return cs_error_set(err, CS_ERR_NOMEM, "ring: out of memory");
    for (int64_t m = 0; m < J; ++m) { /* θ(s_m) - θ0 = π m / n by bisection */
        double target = CS_PI * (double)m / (double)n, lo = 0, hi = 1;
        if (m == 0) { s[m] = 0; continue; }
        for (int it = 0; it < 200 && hi - lo > 1e-16; ++it) {
            double mid = 0.5 * (lo + hi);
            if (ring_theta(def, mid) - th0 < target) lo = mid;
            else hi = mid;
        }
        s[m] = 0.5 * (lo + hi);
    }
    if (!csi_layout_alloc(out, J * n, 2 * n, 2 * n * J, k, 0)) {
        cs_free(s);
        return cs_error_set(err, CS_ERR_NOMEM, "ring: out of memory");
    }
    for (int64_t m = 0; m < J; ++m)
        for (int64_t c = 0; c < n; ++c) {
            double r = def->r_inner + s[m] * (def->r_outer - def->r_inner);
            double th = 2 * CS_PI * (double)c / (double)n + CS_PI * (double)m / (double)n;
            out->xy[2 * (m * n + c)] = r * cos(th), out->xy[2 * (m * n + c) + 1] = r * sin(th);
        }
    int64_t p = 0, seg = 0;
    for (int fam = 0; fam < 2; ++fam)
        for (int64_t c = 0; c < n; ++c) {
            int64_t cv = fam * n + c;
            out->curve_start[cv] = p, out->family[cv] = fam;
            for (int64_t m = 0; m < J; ++m) {
                out->curve_nodes[p++] = m * n + (fam == 0 ? c : (((c - m) % n) + n) % n);
                if (m + 1 < J) {
                    ring_ctx rc = {def, th0, 2 * CS_PI * (double)c / (double)n, fam == 0 ? 1.0 : -1.0, s[m], s[m + 1]};
                    fit_segment(out, seg++, ring_curve, &rc);
                }
            }
        }
    out->curve_start[2 * n] = p;
    cs_free(s);
    csi_layout_finish(out);
    return CS_OK;
}
