/* Cut files of a design's flat beams: outlines with joint holes and labels, packed for cutting,
 * written as SVG, DXF R12 and a beam list CSV (design note in include/cshell/fab.h). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "fab_internal.h"

#define CS_LY_OVERSAMPLE 8

cs_cut_def cs_cut_def_default(void)
{
    return (cs_cut_def){.hole_diameter = 3, .widen = 0, .square_ends = false, .max_step = 0.5,
                        .sheet_width = 600, .sheet_height = 0, .gap = 5, .joint_labels = true,
                        .packing = CS_CUT_PACK_SHAPES};
}

void cs_cut_free(cs_cut_layout *l)
{
    if (!l) return;
    for (int64_t b = 0; b < l->nbeams; ++b) {
        cs_cut_beam *bm = &l->beams[b];
        cs_free(bm->outline), cs_free(bm->holes), cs_free(bm->joint_id), cs_free(bm->joint_s);
        cs_free(bm->joint_flat), cs_free(bm->center), cs_free(bm->labels), cs_free(bm->inner);
    }
    cs_free(l->beams), cs_free(l->sheet_area), cs_free(l->sheet_thickness);
    memset(l, 0, sizeof *l);
}

/* ---------------------------------------------------------------------------------- */
/* Growing point lists */

typedef struct ly_pts {
    double *xy;
    int64_t n, cap;
} ly_pts;

static bool ly_push(ly_pts *p, double x, double y)
{
    if (p->n == p->cap) {
        int64_t cap = p->cap ? 2 * p->cap : 256;
        double *xy = cs_realloc(p->xy, sizeof(double) * 2 * (size_t)cap);
        if (!xy) return false;
        p->xy = xy, p->cap = cap;
    }
    p->xy[2 * p->n] = x, p->xy[2 * p->n + 1] = y;
    ++p->n;
    return true;
}

/* ---------------------------------------------------------------------------------- */
/* Self-intersection (exact orientation tests on doubles, chunked bounding boxes) */

static double ly_orient(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static bool ly_on_segment(const double *a, const double *b, const double *p)
{
    return fmin(a[0], b[0]) <= p[0] && p[0] <= fmax(a[0], b[0]) && fmin(a[1], b[1]) <= p[1] &&
           p[1] <= fmax(a[1], b[1]);
}

static bool ly_segments_meet(const double *a, const double *b, const double *c, const double *d)
{
    double o1 = ly_orient(a, b, c), o2 = ly_orient(a, b, d), o3 = ly_orient(c, d, a),
           o4 = ly_orient(c, d, b);
    if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
    if (o1 == 0 && ly_on_segment(a, b, c)) return true;
    if (o2 == 0 && ly_on_segment(a, b, d)) return true;
    if (o3 == 0 && ly_on_segment(c, d, a)) return true;
    if (o4 == 0 && ly_on_segment(c, d, b)) return true;
    return false;
}

enum { LY_CHUNK = 32 };

/* Bounding boxes (x min, y min, x max, y max) of the closed polygon's edges (n points) by chunks of
 * LY_CHUNK edges; NULL when out of memory. */
static double *ly_chunk_boxes(const double *xy, int64_t n, int64_t *nchunks)
{
    *nchunks = (n + LY_CHUNK - 1) / LY_CHUNK;
    double *box = cs_malloc(sizeof(double) * 4 * (size_t)(*nchunks > 0 ? *nchunks : 1));
    if (!box) return NULL;
    for (int64_t c = 0; c < *nchunks; ++c) {
        double *bx = box + 4 * c;
        bx[0] = bx[1] = INFINITY, bx[2] = bx[3] = -INFINITY;
        for (int64_t e = c * LY_CHUNK; e < (c + 1) * LY_CHUNK && e < n; ++e)
            for (int k = 0; k < 2; ++k) {
                const double *p = xy + 2 * ((e + k) % n);
                bx[0] = fmin(bx[0], p[0]), bx[1] = fmin(bx[1], p[1]);
                bx[2] = fmax(bx[2], p[0]), bx[3] = fmax(bx[3], p[1]);
            }
    }
    return box;
}

/* 1 when an edge of the closed polygon a (na points) meets one of the closed polygon b (nb points)
 * — with b == a, two non-adjacent edges of a — 0 when not, -1 when out of memory. */
static int ly_polygons_meet(const double *a, int64_t na, const double *b, int64_t nb)
{
    bool self = a == b;
    if (na < 2 || nb < 2 || (self && na < 4)) return 0;
    int64_t ca = 0, cb = 0;
    double *boxa = ly_chunk_boxes(a, na, &ca), *boxb = self ? boxa : ly_chunk_boxes(b, nb, &cb);
    if (self) cb = ca;
    if (!boxa || !boxb) {
        cs_free(boxa);
        if (!self) cs_free(boxb);
        return -1;
    }
    bool hit = false;
    for (int64_t c1 = 0; c1 < ca && !hit; ++c1)
        for (int64_t c2 = self ? c1 : 0; c2 < cb && !hit; ++c2) {
            const double *b1 = boxa + 4 * c1, *b2 = boxb + 4 * c2;
            if (b1[0] > b2[2] || b2[0] > b1[2] || b1[1] > b2[3] || b2[1] > b1[3]) continue;
            for (int64_t e1 = c1 * LY_CHUNK; e1 < (c1 + 1) * LY_CHUNK && e1 < na && !hit; ++e1)
                for (int64_t e2 = self && c2 == c1 ? e1 + 1 : c2 * LY_CHUNK;
                     e2 < (c2 + 1) * LY_CHUNK && e2 < nb && !hit; ++e2) {
                    if (self && (e2 == e1 + 1 || (e1 == 0 && e2 == na - 1))) continue; /* adjacent: a shared vertex */
                    hit = ly_segments_meet(a + 2 * e1, a + 2 * ((e1 + 1) % na), b + 2 * e2, b + 2 * ((e2 + 1) % nb));
                }
        }
    cs_free(boxa);
    if (!self) cs_free(boxb);
    return hit;
}

/* 1 when the closed polygon (n points) has two non-adjacent edges that meet, 0 when not, -1 when
 * out of memory. */
static int ly_self_intersects(const double *xy, int64_t n)
{
    return ly_polygons_meet(xy, n, xy, n);
}

bool cs_cut_polygon_self_intersects(const double *xy, int64_t n)
{
    return ly_self_intersects(xy, n) != 0; /* out of memory: cannot tell, report the worst */
}

/* ---------------------------------------------------------------------------------- */
/* One beam */

/* Cosine bump of the widening: 1 on [0, a], down to 0 at a + t. */
static double ly_bump(double x, double a, double t)
{
    x = fabs(x);
    if (x <= a) return 1;
    if (x >= a + t) return 0;
    return 0.5 * (1 + cos(CS_PI * (x - a) / t));
}


/* Point and tangent angle (degrees) at arc length at along the polyline (arc lengths S). */
static void ly_point_at(const double *line, const double *S, int64_t m, double at, double *xy, double *deg)
{
    int64_t i = 0;
    while (i + 2 < m && S[i + 1] < at) ++i;
    double u = S[i + 1] > S[i] ? (at - S[i]) / (S[i + 1] - S[i]) : 0;
    u = fmax(0, fmin(1, u));
    xy[0] = line[2 * i] + u * (line[2 * i + 2] - line[2 * i]);
    xy[1] = line[2 * i + 1] + u * (line[2 * i + 3] - line[2 * i + 1]);
    *deg = atan2(line[2 * i + 3] - line[2 * i + 1], line[2 * i + 2] - line[2 * i]) * 180 / CS_PI;
}

/* Closest approach of the centreline to itself between points more than 2 pi hmax apart along it
 * (farther than any bend of radius >= hmax can bring them; around a closed one, the shorter way),
 * on at most about 3000 of its points. */
static void ly_near(const double *line, const double *S, int64_t m, double hmax, bool closed, cs_cut_beam *bm)
{
    bm->near_distance = INFINITY, bm->near_s[0] = bm->near_s[1] = 0;
    int64_t stride = m / 3000 + 1;
    for (int64_t i = 0; i < m; i += stride)
        for (int64_t j = i + stride; j < m; j += stride) {
            double apart = closed ? fmin(S[j] - S[i], S[m - 1] - S[j] + S[i]) : S[j] - S[i];
            if (apart <= 2 * CS_PI * hmax) continue;
            double d = hypot(line[2 * j] - line[2 * i], line[2 * j + 1] - line[2 * i + 1]);
            if (d < bm->near_distance) bm->near_distance = d, bm->near_s[0] = S[i], bm->near_s[1] = S[j];
        }
}

/* Signed area of the closed polygon (n points): > 0 counter-clockwise. */
static double ly_area(const double *xy, int64_t n)
{
    double a = 0;
    for (int64_t i = 0; i < n; ++i) {
        const double *p = xy + 2 * i, *q = xy + 2 * ((i + 1) % n);
        a += 0.5 * (p[0] * q[1] - q[0] * p[1]);
    }
    return a;
}

static void ly_reverse(double *xy, int64_t n)
{
    for (int64_t a = 0, b = n - 1; a < b; ++a, --b)
        for (int k = 0; k < 2; ++k) {
            double t = xy[2 * a + k];
            xy[2 * a + k] = xy[2 * b + k], xy[2 * b + k] = t;
        }
}

/* The arc length s wrapped into [0, L) around a closed centreline (unchanged when open). */
static double ly_wrap(double s, double L, bool closed)
{
    return closed && L > 0 ? s - L * floor(s / L) : s;
}

cs_status csi_fab_outline(const cs_cut_def *def, double half, const double *line, int64_t m, const double *joint_s,
                          int64_t njs, const char *const *hole_text, cs_cut_beam *bm, cs_error *err)
{
    bool closed = bm->closed; /* a ring: its centreline ends on its first point again */
    int64_t mm = closed ? m - 1 : m; /* distinct points */
    double *S = cs_malloc(sizeof(double) * (size_t)m), *h = cs_malloc(sizeof(double) * (size_t)m),
           *nrm = cs_malloc(sizeof(double) * 2 * (size_t)m);
    ly_pts out = {0};
    cs_status st = S && h && nrm ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (st != CS_OK) goto done;
    S[0] = 0;
    for (int64_t i = 1; i < m; ++i)
        S[i] = S[i - 1] + hypot(line[2 * i] - line[2 * i - 2], line[2 * i + 1] - line[2 * i - 1]);
    bm->length = S[m - 1];
    double L = S[m - 1];
    /* half width (around a closed centreline the joints' neighbours and distances wrap) */
    double rh = 0.5 * def->hole_diameter, taper = 2 * half;
    for (int64_t i = 0; i < m; ++i) {
        double w = 0;
        for (int64_t j = 0; j < njs; ++j) {
            double gap = INFINITY; /* to the neighbouring joints */
            if (j > 0) gap = fmin(gap, joint_s[j] - joint_s[j - 1]);
            if (j + 1 < njs) gap = fmin(gap, joint_s[j + 1] - joint_s[j]);
            if (closed && (j == 0 || j + 1 == njs)) gap = fmin(gap, joint_s[0] + L - joint_s[njs - 1]);
            double a = rh, t = taper, lim = 0.45 * gap;
            if (a + t > lim) a *= lim / (a + t), t *= lim / (a + t);
            double x = S[i] - joint_s[j];
            if (closed && L > 0) x -= L * round(x / L);
            w = fmax(w, ly_bump(x, a, t));
        }
        h[i] = half + 0.5 * def->widen * w;
    }
    /* vertex normals (left), scaled so that the sides stay at distance h from the edges */
    bm->min_radius = INFINITY, bm->max_half_width = 0;
    for (int64_t i = 0; i < m; ++i) {
        /* neighbours: around a closed centreline, point m - 1 is point 0 again */
        int64_t ip = i > 0 ? i - 1 : closed ? mm - 1 : -1, in = i + 1 < m ? i + 1 : closed ? 1 : -1;
        double t0[2] = {0, 0}, t1[2] = {0, 0};
        if (ip >= 0) t0[0] = line[2 * i] - line[2 * ip], t0[1] = line[2 * i + 1] - line[2 * ip + 1];
        if (in >= 0) t1[0] = line[2 * in] - line[2 * i], t1[1] = line[2 * in + 1] - line[2 * i + 1];
        double l0 = hypot(t0[0], t0[1]), l1 = hypot(t1[0], t1[1]);
        if (l0 > 0) t0[0] /= l0, t0[1] /= l0;
        if (l1 > 0) t1[0] /= l1, t1[1] /= l1;
        if (ip < 0) t0[0] = t1[0], t0[1] = t1[1];
        if (in < 0) t1[0] = t0[0], t1[1] = t0[1];
        double n[2] = {-(t0[1] + t1[1]), t0[0] + t1[0]}, ln = hypot(n[0], n[1]);
        if (!(ln > 1e-12)) n[0] = -t1[1], n[1] = t1[0], ln = 1;
        n[0] /= ln, n[1] /= ln;
        double c = fmax(n[0] * -t1[1] + n[1] * t1[0], 0.5); /* cos of half the turn, at most 2x */
        nrm[2 * i] = n[0] / c, nrm[2 * i + 1] = n[1] / c;
        double cr = t0[0] * t1[1] - t0[1] * t1[0];
        if (ip >= 0 && in >= 0 && fabs(cr) > 1e-15) {
            /* circumradius of the three vertices */
            double ax = line[2 * ip], ay = line[2 * ip + 1], bx = line[2 * i], by = line[2 * i + 1],
                   qx = line[2 * in], qy = line[2 * in + 1];
            double ab = hypot(bx - ax, by - ay), bc = hypot(qx - bx, qy - by), ac = hypot(qx - ax, qy - ay);
            double area2 = fabs((bx - ax) * (qy - ay) - (by - ay) * (qx - ax));
            if (area2 > 0) bm->min_radius = fmin(bm->min_radius, ab * bc * ac / (2 * area2));
        }
        bm->max_half_width = fmax(bm->max_half_width, h[i]);
    }
    double step = def->max_step;
    bool ok = true;
    if (closed) { /* a ring: the two sides are two loops, no caps */
        ly_pts side[2] = {{0}, {0}};
        for (int64_t i = 0; i < mm && ok; ++i)
            for (int k = 0; k < 2 && ok; ++k) {
                double sg = k ? -1 : 1;
                ok = ly_push(&side[k], line[2 * i] + sg * h[i] * nrm[2 * i],
                             line[2 * i + 1] + sg * h[i] * nrm[2 * i + 1]);
            }
        /* the left side of a counter-clockwise centreline is the inner loop (then reversed: clockwise),
         * of a clockwise one the outer loop (reversed: counter-clockwise) */
        bool ccw = ly_area(line, mm) > 0;
        if (ok) ly_reverse(side[0].xy, side[0].n);
        bm->outline = side[ccw ? 1 : 0].xy, bm->npoints = side[ccw ? 1 : 0].n;
        bm->inner = side[ccw ? 0 : 1].xy, bm->ninner = side[ccw ? 0 : 1].n;
        if (!ok) {
            st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
            goto done;
        }
    }
    /* the outline: left side forward, end cap, right side back, start cap (clockwise), then reversed */
    for (int64_t i = 0; i < m && ok && !closed; ++i)
        ok = ly_push(&out, line[2 * i] + h[i] * nrm[2 * i], line[2 * i + 1] + h[i] * nrm[2 * i + 1]);
    for (int end = 1; end >= 0 && ok && !closed; --end) {
        int64_t i = end ? m - 1 : 0;
        double n[2] = {nrm[2 * i], nrm[2 * i + 1]}, ln = hypot(n[0], n[1]);
        n[0] /= ln, n[1] /= ln;
        double sg = end ? 1 : -1; /* the cap starts on +n at the end, on -n at the start */
        double tx = sg * n[1], ty = -sg * n[0]; /* outward tangent */
        double px = line[2 * i], py = line[2 * i + 1], r = h[i];
        if (def->square_ends) {
            ok = ly_push(&out, px + sg * r * n[0] + r * tx, py + sg * r * n[1] + r * ty) &&
                 ly_push(&out, px - sg * r * n[0] + r * tx, py - sg * r * n[1] + r * ty);
        } else {
            int64_t k = (int64_t)ceil(CS_PI * r / step);
            if (k < 8) k = 8;
            double a0 = atan2(sg * n[1], sg * n[0]);
            for (int64_t u = 1; u < k && ok; ++u) {
                double a = a0 - CS_PI * (double)u / (double)k;
                ok = ly_push(&out, px + r * cos(a), py + r * sin(a));
            }
        }
        if (end)
            for (int64_t j = m - 1; j >= 0 && ok; --j)
                ok = ly_push(&out, line[2 * j] - h[j] * nrm[2 * j], line[2 * j + 1] - h[j] * nrm[2 * j + 1]);
    }
    if (!ok) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        goto done;
    }
    if (!closed) {
        ly_reverse(out.xy, out.n);
        bm->outline = out.xy, bm->npoints = out.n;
        out.xy = NULL;
    }
    bm->area = ly_area(bm->outline, bm->npoints) + (closed ? ly_area(bm->inner, bm->ninner) : 0);
    ly_near(line, S, m, bm->max_half_width, closed, bm);
    /* label: the middle of the longest free stretch between joints and ends (around a ring, between
     * consecutive joints, the last to the first included) */
    double best = -1, at = 0.5 * L;
    for (int64_t j = closed && njs > 0 ? 1 : 0; j <= njs; ++j) {
        double a = j == 0 ? 0 : joint_s[j - 1], b = j < njs ? joint_s[j] : closed && njs > 0 ? joint_s[0] + L : L;
        if (b - a > best) best = b - a, at = ly_wrap(0.5 * (a + b), L, closed);
    }
    ly_point_at(line, S, m, at, bm->label_at, &bm->label_angle_deg);
    bm->label_height = fmin(half, 6.0);
    /* engraved: the name, then each joint's ID beside its hole, on the side with more room */
    bm->labels = cs_calloc((size_t)njs + 1, sizeof *bm->labels);
    if (!bm->labels) {
        st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        goto done;
    }
    cs_cut_label *lb = &bm->labels[0];
    snprintf(lb->text, sizeof lb->text, "%s", bm->label);
    lb->at[0] = bm->label_at[0], lb->at[1] = bm->label_at[1];
    lb->angle_deg = bm->label_angle_deg, lb->height = bm->label_height;
    bm->nlabels = 1;
    for (int64_t j = 0; j < njs && def->joint_labels && def->hole_diameter > 0; ++j) {
        if (hole_text && !hole_text[j][0]) continue;
        lb = &bm->labels[bm->nlabels++];
        if (hole_text) snprintf(lb->text, sizeof lb->text, "%s", hole_text[j]);
        else snprintf(lb->text, sizeof lb->text, "%" PRId64, bm->joint_id[j]);
        lb->height = 0.75 * bm->label_height;
        double wrap = closed ? joint_s[0] + L - joint_s[njs - 1] : 0; /* around a ring, last to first */
        double before = j > 0 ? joint_s[j] - joint_s[j - 1] : closed ? wrap : joint_s[j];
        double after = j + 1 < njs ? joint_s[j + 1] - joint_s[j] : closed ? wrap : L - joint_s[j];
        double off = rh + 0.5 * lb->height + 0.5 * csi_fab_stroke_width(lb->text, lb->height);
        double at_s = ly_wrap(joint_s[j] + (after >= before ? off : -off), L, closed);
        ly_point_at(line, S, m, at_s, lb->at, &lb->angle_deg);
    }
done:
    cs_free(S), cs_free(h), cs_free(nrm), cs_free(out.xy);
    return st;
}

void csi_fab_move(cs_cut_beam *b, double ang, double dx, double dy)
{
    double c = cos(ang), s = sin(ang);
    double *sets[4] = {b->outline, b->holes, b->label_at, b->inner};
    int64_t counts[4] = {b->npoints, b->nholes, 1, b->ninner};
    for (int k = 0; k < 4; ++k)
        for (int64_t i = 0; i < counts[k]; ++i) {
            double *p = sets[k] + 2 * i, x = p[0], y = p[1];
            p[0] = c * x - s * y + dx, p[1] = s * x + c * y + dy;
        }
    for (int64_t i = 0; i < b->nlabels; ++i) {
        double *p = b->labels[i].at, x = p[0], y = p[1];
        p[0] = c * x - s * y + dx, p[1] = s * x + c * y + dy;
        b->labels[i].angle_deg += ang * 180 / CS_PI;
    }
    double *t = b->to_sheet, r[6] = {c * t[0] - s * t[3], c * t[1] - s * t[4], c * t[2] - s * t[5] + dx,
                                     s * t[0] + c * t[3], s * t[1] + c * t[4], s * t[2] + c * t[5] + dy};
    memcpy(t, r, sizeof r);
    b->label_angle_deg += ang * 180 / CS_PI;
    b->bbox[0] = b->bbox[1] = INFINITY, b->bbox[2] = b->bbox[3] = -INFINITY;
    for (int64_t i = 0; i < b->npoints; ++i) {
        const double *p = b->outline + 2 * i;
        b->bbox[0] = fmin(b->bbox[0], p[0]), b->bbox[1] = fmin(b->bbox[1], p[1]);
        b->bbox[2] = fmax(b->bbox[2], p[0]), b->bbox[3] = fmax(b->bbox[3], p[1]);
    }
}

double *csi_fab_joint_tangents(const cs_cut_layout *l, int64_t *njoints)
{
    int64_t nj = 0;
    for (int64_t b = 0; b < l->nbeams; ++b)
        for (int64_t k = 0; k < l->beams[b].njoints; ++k)
            if (l->beams[b].joint_id[k] + 1 > nj) nj = l->beams[b].joint_id[k] + 1;
    *njoints = nj;
    double *t = cs_calloc((size_t)(nj ? nj : 1), 8 * sizeof *t);
    if (!t) return NULL;
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        for (int64_t k = 0; k < bm->njoints; ++k) {
            int64_t i = 0; /* the centreline point nearest to the joint */
            double best = INFINITY;
            const double *p = bm->joint_flat + 2 * k;
            for (int64_t c = 0; c < bm->ncenter; ++c) {
                double d = hypot(bm->center[2 * c] - p[0], bm->center[2 * c + 1] - p[1]);
                if (d < best) best = d, i = c;
            }
            /* a ring's centreline ends on its first point again: its neighbours wrap around */
            int64_t last = bm->ncenter - 1, a = i > 0 ? i - 1 : bm->closed && last > 1 ? last - 1 : i,
                    c = i < last ? i + 1 : bm->closed && last > 1 ? 1 : i;
            double *u = t + 8 * bm->joint_id[k], dx = bm->center[2 * c] - bm->center[2 * a],
                   dy = bm->center[2 * c + 1] - bm->center[2 * a + 1], n = hypot(dx, dy);
            if (n > 0) u[2 * bm->family] = dx / n, u[2 * bm->family + 1] = dy / n;
            u[4] = p[0], u[5] = p[1];
            u[6 + bm->family] = bm->closed ? 0 : i == 0 ? -1 : i == last ? 1 : 0;
        }
    }
    return t;
}

double cs_cut_mean_opening_angle(const cs_cut_layout *l)
{
    int64_t nj = 0, n = 0;
    double *t = csi_fab_joint_tangents(l, &nj), sum = 0;
    for (int64_t j = 0; t && j < nj; ++j) {
        const double *u = t + 8 * j;
        double cr = u[0] * u[3] - u[1] * u[2], dt = u[0] * u[2] + u[1] * u[3];
        if (cr == 0 && dt == 0) continue; /* not a joint of two beams */
        sum += fabs(atan2(cr, dt)), ++n;
    }
    cs_free(t);
    return n ? sum / (double)n : NAN;
}

/* ---------------------------------------------------------------------------------- */
/* The whole layout */

cs_status cs_cut_def_check(const cs_cut_def *d, double beam_width, const char **field, cs_error *err)
{
    const char *bad = NULL;
    double W = 1e3 * beam_width;
    cs_status st = CS_OK;
    if (!d) {
        st = cs_error_set(err, CS_ERR_INVALID, "layout: NULL options");
    } else if (!(d->hole_diameter >= 0) || !isfinite(d->hole_diameter)) {
        bad = "hole_diameter";
        st = cs_error_set(err, CS_ERR_INVALID, "the hole diameter must be >= 0, got %g mm", d->hole_diameter);
    } else if (!(d->widen >= 0) || !isfinite(d->widen)) {
        bad = "widen";
        st = cs_error_set(err, CS_ERR_INVALID, "the widening must be >= 0, got %g mm", d->widen);
    } else if (!(d->widen <= CS_CUT_MAX_WIDEN * W)) {
        bad = "widen";
        st = cs_error_set(err, CS_ERR_INVALID, "the widening %g mm is more than %d times the beam width (%g mm)",
                          d->widen, CS_CUT_MAX_WIDEN, W);
    } else if (!(d->hole_diameter < W + d->widen)) {
        bad = "hole_diameter";
        st = cs_error_set(err, CS_ERR_INVALID, "the %g mm hole does not fit in the beam (%g mm wide, %g mm at the "
                          "joints with the widening)", d->hole_diameter, W, W + d->widen);
    } else if (!(d->max_step > 0) || !isfinite(d->max_step)) {
        bad = "max_step";
        st = cs_error_set(err, CS_ERR_INVALID, "the step must be > 0, got %g mm", d->max_step);
    } else if (!(d->sheet_width > 0) || !isfinite(d->sheet_width)) {
        bad = "sheet_width";
        st = cs_error_set(err, CS_ERR_INVALID, "the sheet width must be > 0, got %g mm", d->sheet_width);
    } else if (!(d->sheet_height >= 0) || !isfinite(d->sheet_height)) {
        bad = "sheet_height";
        st = cs_error_set(err, CS_ERR_INVALID, "the sheet height must be >= 0 (0: unbounded), got %g mm",
                          d->sheet_height);
    } else if (!(d->gap >= 0) || !(d->gap <= d->sheet_width)) {
        bad = "gap";
        st = cs_error_set(err, CS_ERR_INVALID, "the gap %g mm must be >= 0 and at most the sheet width (%g mm)", d->gap,
                          d->sheet_width);
    } else if (d->packing != CS_CUT_PACK_SHAPES && d->packing != CS_CUT_PACK_BOXES) {
        bad = "packing";
        st = cs_error_set(err, CS_ERR_INVALID, "unknown packing %d (shapes or boxes)", (int)d->packing);
    }
    if (field) *field = bad;
    return st;
}

/* Outline points of every beam before building it: the centreline at max_step, both sides, the
 * caps. CS_ERR_INVALID when a beam or the layout is beyond the bounds of cshell/fab.h. */
static cs_status ly_check_size(const cs_cut_source *src, const cs_cut_def *def, const double *P, int64_t np,
                               cs_error *err)
{
    double total = 0, cap = 2 * fmax(8, CS_PI * 0.5 * (1e3 * src->beam_width + def->widen) / def->max_step);
    int64_t number[2] = {0, 0};
    for (int64_t c = 0, s = 0; c < src->design->ncurves; ++c) {
        ++number[src->family[c] ? 1 : 0];
        double len = 0;
        int64_t nseg = cs_design_curve_nsegments(&src->design->curves[c]);
        for (int64_t k = 0; k < nseg; ++k, ++s)
            for (int64_t i = 1; i < np; ++i) {
                const double *p = P + 2 * (np * s + i);
                len += 1e3 * hypot(p[0] - p[-2], p[1] - p[-1]);
            }
        double n = 2 * (len / def->max_step + (double)(np * nseg)) + cap;
        if (!(n <= CS_CUT_MAX_BEAM_POINTS))
            return cs_error_set(err, CS_ERR_INVALID, "layout: beam %c%" PRId64 " is %.4g mm long: its outline would need "
                                "%.3g points at %g mm steps (at most %d)", src->family[c] ? 'B' : 'A',
                                number[src->family[c] ? 1 : 0], len, n,
                                def->max_step, CS_CUT_MAX_BEAM_POINTS);
        total += n;
    }
    if (!(total <= CS_CUT_MAX_POINTS))
        return cs_error_set(err, CS_ERR_INVALID, "layout: the beams' outlines would need %.3g points at %g mm steps "
                            "(at most %d)", total, def->max_step, CS_CUT_MAX_POINTS);
    return CS_OK;
}

cs_status cs_cut_build(const cs_cut_source *src, const cs_cut_def *def_in, cs_cut_layout *out, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "layout: NULL output");
    memset(out, 0, sizeof *out);
    if (!src || !src->design || !src->q || !src->family) return cs_error_set(err, CS_ERR_INVALID, "layout: NULL design");
    cs_cut_def def = def_in ? *def_in : cs_cut_def_default();
    double W = src->beam_width * 1e3;
    cs_status st = cs_cut_def_check(&def, src->beam_width, NULL, err);
    if (st != CS_OK) return st;
    cs_design_def dd = *src->design;
    dd.oversample = CS_LY_OVERSAMPLE;
    cs_design *d = cs_design_create(&dd, err);
    if (!d) return err ? err->status : CS_ERR_INVALID;
    int64_t ns = cs_design_nsegments(d), np = cs_design_segment_npoints(d), nc = src->design->ncurves;
    double *P = cs_malloc(sizeof(double) * (size_t)cs_design_nsamples(d));
    double *js = cs_malloc(sizeof(double) * (size_t)(ns + 1));
    out->beams = cs_calloc((size_t)nc, sizeof *out->beams);
    ly_pts line = {0};
    if (!P || !js || !out->beams) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    else out->nbeams = nc;
    if (st == CS_OK) st = cs_design_sample(d, src->q, P, NULL, err);
    if (st == CS_OK) st = ly_check_size(src, &def, P, np, err);
    int64_t number[2] = {0, 0};
    for (int64_t c = 0, s = 0; c < nc && st == CS_OK; ++c) {
        cs_cut_beam *bm = &out->beams[c];
        bm->curve = c, bm->family = src->family[c] ? 1 : 0, bm->number = ++number[bm->family];
        snprintf(bm->label, sizeof bm->label, "%c%" PRId64, bm->family ? 'B' : 'A', bm->number);
        bm->to_sheet[0] = bm->to_sheet[4] = 1;
        bm->closed = src->design->curves[c].closed;
        line.n = 0;
        int64_t njs = 0, nseg = cs_design_curve_nsegments(&src->design->curves[c]);
        size_t nj1 = (size_t)(nseg + 1);
        bm->holes = cs_malloc(sizeof(double) * 2 * nj1);
        bm->joint_flat = cs_malloc(sizeof(double) * 2 * nj1);
        bm->joint_s = cs_malloc(sizeof(double) * nj1);
        bm->joint_id = cs_malloc(sizeof(int64_t) * nj1);
        if (!bm->holes || !bm->joint_flat || !bm->joint_s || !bm->joint_id)
            st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        bool ok = st == CS_OK;
        double len = 0;
        for (int64_t k = 0; k < nseg && ok; ++k, ++s) {
            const double *p = P + 2 * np * s;
            for (int64_t i = k == 0 ? 0 : 1; i < np && ok; ++i) {
                double x = 1e3 * p[2 * i], y = 1e3 * p[2 * i + 1];
                if (line.n > 0) {
                    double px = line.xy[2 * line.n - 2], py = line.xy[2 * line.n - 1], l = hypot(x - px, y - py);
                    int64_t sub = (int64_t)ceil(l / def.max_step);
                    for (int64_t u = 1; u < sub && ok; ++u)
                        ok = ly_push(&line, px + (x - px) * (double)u / (double)sub,
                                        py + (y - py) * (double)u / (double)sub);
                    len += l;
                }
                if (ok) ok = ly_push(&line, x, y);
            }
            for (int e = 0; e < 2; ++e) { /* joints at the segment's ends (each once; a ring ends on its first) */
                if ((e == 0 && k > 0) || (e == 1 && bm->closed && k + 1 == nseg)) continue;
                int64_t node = src->design->curves[c].nodes[k + e], joint = cs_design_node_joint(d, node);
                if (joint < 0) continue;
                js[njs] = e == 0 ? 0 : len;
                bm->holes[2 * njs] = 1e3 * src->q[2 * node], bm->holes[2 * njs + 1] = 1e3 * src->q[2 * node + 1];
                bm->joint_flat[2 * njs] = bm->holes[2 * njs], bm->joint_flat[2 * njs + 1] = bm->holes[2 * njs + 1];
                bm->joint_id[njs] = joint, bm->joint_s[njs] = js[njs];
                ++njs;
            }
        }
        if (ok && bm->closed && line.n > 1) /* the ring's last sample is its first: make it exactly so */
            line.xy[2 * line.n - 2] = line.xy[0], line.xy[2 * line.n - 1] = line.xy[1];
        if (!ok && st == CS_OK) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        if (st != CS_OK) break;
        bm->nholes = def.hole_diameter > 0 ? njs : 0, bm->njoints = njs;
        bm->center = cs_malloc(sizeof(double) * 2 * (size_t)line.n);
        if (!bm->center) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        else memcpy(bm->center, line.xy, sizeof(double) * 2 * (size_t)line.n), bm->ncenter = line.n;
        if (st == CS_OK) st = csi_fab_outline(&def, 0.5 * W, line.xy, line.n, js, njs, NULL, bm, err);
        /* a ring: each loop, and the two loops against each other */
        int crossing = st == CS_OK ? ly_self_intersects(bm->outline, bm->npoints) : 0;
        if (crossing == 0 && st == CS_OK && bm->closed) crossing = ly_self_intersects(bm->inner, bm->ninner);
        if (crossing == 0 && st == CS_OK && bm->closed)
            crossing = ly_polygons_meet(bm->outline, bm->npoints, bm->inner, bm->ninner);
        if (crossing < 0) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        bm->self_intersecting = crossing > 0;
        if (st == CS_OK) {
            const double *a = line.xy, *b = line.xy + 2 * (line.n - 1);
            csi_fab_move(bm, -atan2(b[1] - a[1], b[0] - a[0]), 0, 0);
        }
    }
    out->hole_diameter = def.hole_diameter;
    if (st == CS_OK) st = csi_fab_pack(out, &def, err);
    cs_free(P), cs_free(js), cs_free(line.xy);
    cs_design_destroy(&d);
    if (st != CS_OK) cs_cut_free(out);
    return st;
}
