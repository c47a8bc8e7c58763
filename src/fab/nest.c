/* True-shape nesting of the flat beams: bottom-left fill of the beam outlines on an occupancy
 * raster that never lets two outlines come closer than the gap, then an exact slide down and to
 * the left against the placed outlines (design note in include/cshell/fab.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fab_internal.h"

/* ---------------------------------------------------------------------------------- */
/* Bit rasters */

typedef struct ns_mask {
    int64_t w, h, words; /* cells across, rows, 64-bit words per row */
    uint64_t *bits;
} ns_mask;

static bool mask_init(ns_mask *m, int64_t w, int64_t h)
{
    m->w = w, m->h = h, m->words = (w + 63) / 64;
    m->bits = cs_calloc((size_t)(m->words * h > 0 ? m->words * h : 1), sizeof *m->bits);
    return m->bits != NULL;
}

static void mask_set(ns_mask *m, int64_t x, int64_t y)
{
    if (x >= 0 && y >= 0 && x < m->w && y < m->h) m->bits[y * m->words + x / 64] |= UINT64_C(1) << (x % 64);
}

static bool mask_get(const ns_mask *m, int64_t x, int64_t y)
{
    return (m->bits[y * m->words + x / 64] >> (x % 64)) & 1;
}

/* Grow the raster to h rows (the new rows empty). */
static bool mask_rows(ns_mask *m, int64_t h)
{
    uint64_t *b = cs_realloc(m->bits, sizeof *b * (size_t)(m->words * h));
    if (!b) return false;
    memset(b + m->words * m->h, 0, sizeof *b * (size_t)(m->words * (h - m->h)));
    m->bits = b, m->h = h;
    return true;
}

typedef struct ns_cross {
    int64_t row;
    double x;
} ns_cross;

static int ns_cross_order(const void *a, const void *b)
{
    const ns_cross *p = a, *q = b;
    if (p->row != q->row) return p->row < q->row ? -1 : 1;
    return p->x < q->x ? -1 : p->x > q->x;
}

/* Mark the cells of m (size res, cell (0, 0) at [ox, ox + res) x [oy, oy + res)) that the region
 * bounded by the closed polygon xy (n points) and, for a ring, its inner loop xy2 (n2 points, else
 * 0) touches, as far as sampling can tell: the cells of points at most res / 2 apart along the
 * edges, and the cells whose centre is inside (scanlines through the cell centres, even-odd over
 * both loops: a ring's hole stays free). Every point of the region is then in a marked cell or in
 * one of its 8 neighbours. */
static bool mask_polygon(ns_mask *m, const double *xy, int64_t n, const double *xy2, int64_t n2, double ox, double oy,
                         double res)
{
    int64_t nc = 0;
    for (int64_t e = 0; e < n + n2; ++e) {
        const double *P = e < n ? xy : xy2;
        int64_t np = e < n ? n : n2, i = e < n ? e : e - n;
        const double *a = P + 2 * i, *b = P + 2 * ((i + 1) % np);
        double y0 = (fmin(a[1], b[1]) - oy) / res - 0.5, y1 = (fmax(a[1], b[1]) - oy) / res - 0.5;
        nc += (int64_t)(floor(y1) - floor(y0));
        int64_t k = (int64_t)ceil(hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * res));
        for (int64_t j = 0; j <= k; ++j) {
            double t = k ? (double)j / (double)k : 0;
            mask_set(m, (int64_t)floor((a[0] + t * (b[0] - a[0]) - ox) / res),
                     (int64_t)floor((a[1] + t * (b[1] - a[1]) - oy) / res));
        }
    }
    ns_cross *c = cs_malloc(sizeof *c * (size_t)(nc > 0 ? nc : 1));
    if (!c) return false;
    int64_t k = 0;
    for (int64_t e = 0; e < n + n2; ++e) { /* rows whose centre line y = oy + (r + 1/2) res the edge crosses */
        const double *P = e < n ? xy : xy2;
        int64_t np = e < n ? n : n2, i = e < n ? e : e - n;
        const double *a = P + 2 * i, *b = P + 2 * ((i + 1) % np);
        double ya = (a[1] - oy) / res - 0.5, yb = (b[1] - oy) / res - 0.5;
        double lo = fmin(ya, yb), hi = fmax(ya, yb);
        for (double r = floor(lo) + 1; r <= floor(hi) && k < nc; ++r) {
            double t = (r - ya) / (yb - ya);
            c[k++] = (ns_cross){(int64_t)r, a[0] + t * (b[0] - a[0])};
        }
    }
    qsort(c, (size_t)k, sizeof *c, ns_cross_order);
    for (int64_t i = 0; i + 1 < k; i += 2) {
        if (c[i].row != c[i + 1].row) { /* an unpaired crossing (rounding at a vertex): skip it */
            --i;
            continue;
        }
        int64_t x0 = (int64_t)ceil((c[i].x - ox) / res - 0.5), x1 = (int64_t)floor((c[i + 1].x - ox) / res - 0.5);
        for (int64_t x = x0; x <= x1; ++x) mask_set(m, x, c[i].row);
    }
    cs_free(c);
    return true;
}

/* out = src grown by d cells in every direction (Chebyshev): out cell (x + d, y + d) is the
 * centre of the (2 d + 1)^2 block that src cell (x, y) marks. */
static bool mask_dilate(const ns_mask *src, int64_t d, ns_mask *out)
{
    ns_mask row;
    if (!mask_init(out, src->w + 2 * d, src->h + 2 * d)) return false;
    if (!mask_init(&row, src->w + 2 * d, src->h)) {
        cs_free(out->bits);
        out->bits = NULL;
        return false;
    }
    for (int64_t y = 0; y < src->h; ++y)
        for (int64_t x = 0; x < src->w; ++x)
            if (mask_get(src, x, y))
                for (int64_t u = 0; u <= 2 * d; ++u) mask_set(&row, x + u, y);
    for (int64_t y = 0; y < src->h; ++y)
        for (int64_t v = 0; v <= 2 * d; ++v) {
            uint64_t *o = out->bits + (y + v) * out->words;
            const uint64_t *r = row.bits + y * row.words;
            for (int64_t w = 0; w < out->words; ++w) o[w] |= r[w];
        }
    cs_free(row.bits);
    return true;
}

/* True when m with its cell (0, 0) on cell (cx, cy) of occ covers a marked cell of occ. */
static bool mask_hits(const ns_mask *occ, const ns_mask *m, int64_t cx, int64_t cy)
{
    int s = (int)(cx & 63);
    int64_t q0 = cx >> 6;
    for (int64_t r = 0; r < m->h; ++r) {
        const uint64_t *o = occ->bits + (cy + r) * occ->words, *p = m->bits + r * m->words;
        for (int64_t w = 0; w < m->words; ++w) {
            if (!p[w]) continue;
            int64_t q = q0 + w;
            uint64_t ob = q < occ->words ? o[q] >> s : 0;
            if (s && q + 1 < occ->words) ob |= o[q + 1] << (64 - s);
            if (ob & p[w]) return true;
        }
    }
    return false;
}

/* ---------------------------------------------------------------------------------- */
/* Exact clearance of two outlines */

static double seg_point2(const double *a, const double *b, const double *p)
{
    double ux = b[0] - a[0], uy = b[1] - a[1], vx = p[0] - a[0], vy = p[1] - a[1], uu = ux * ux + uy * uy;
    double t = uu > 0 ? fmin(1, fmax(0, (ux * vx + uy * vy) / uu)) : 0;
    double dx = vx - t * ux, dy = vy - t * uy;
    return dx * dx + dy * dy;
}

static double cross3(const double *a, const double *b, const double *c)
{
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

/* Squared distance between segments ab and cd (0 when they cross or touch). */
static double seg_seg2(const double *a, const double *b, const double *c, const double *d)
{
    double d1 = cross3(a, b, c), d2 = cross3(a, b, d), d3 = cross3(c, d, a), d4 = cross3(c, d, b);
    if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return 0;
    return fmin(fmin(seg_point2(a, b, c), seg_point2(a, b, d)), fmin(seg_point2(c, d, a), seg_point2(c, d, b)));
}

static bool point_in(const double *xy, int64_t n, double x, double y)
{
    bool in = false;
    for (int64_t i = 0, j = n - 1; i < n; j = i++) {
        const double *a = xy + 2 * i, *b = xy + 2 * j;
        if ((a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1])) in = !in;
    }
    return in;
}

/* An outline (and a ring's inner loop, n2 points, else 0) moved by (dx, dy), with its bounding box
 * there. Its edges: the outline's 0 .. n - 1, then the inner loop's. */
typedef struct ns_poly {
    const double *xy, *xy2;
    int64_t n, n2;
    double dx, dy, bb[4];
} ns_poly;

static ns_poly poly_of(const cs_cut_beam *b, double dx, double dy)
{
    return (ns_poly){b->outline, b->inner, b->npoints, b->ninner, dx, dy,
                     {b->bbox[0] + dx, b->bbox[1] + dy, b->bbox[2] + dx, b->bbox[3] + dy}};
}

static void edge_of(const ns_poly *p, int64_t e, double *a, double *b)
{
    const double *P = e < p->n ? p->xy : p->xy2;
    int64_t n = e < p->n ? p->n : p->n2, i = e < p->n ? e : e - p->n;
    const double *u = P + 2 * i, *v = P + 2 * ((i + 1) % n);
    a[0] = u[0] + p->dx, a[1] = u[1] + p->dy, b[0] = v[0] + p->dx, b[1] = v[1] + p->dy;
}

/* The point (x, y) is in p's material: inside its outline and, for a ring, not in its hole. */
static bool material_in(const ns_poly *p, double x, double y)
{
    x -= p->dx, y -= p->dy;
    return point_in(p->xy, p->n, x, y) && !(p->n2 > 0 && point_in(p->xy2, p->n2, x, y));
}

static bool edge_meets(const double *a, const double *b, const double *r)
{
    return fmax(a[0], b[0]) >= r[0] && fmin(a[0], b[0]) <= r[2] && fmax(a[1], b[1]) >= r[1] && fmin(a[1], b[1]) <= r[3];
}

/* 1 when the outlines p and q are at least gap apart (more than 0 apart for a gap of 0) and
 * neither lies inside the other (in a ring's hole is not inside it), 0 when not, -1 when out of
 * memory. Only the edges near the
 * region where the two boxes, grown by the gap, overlap can be closer than the gap: q's are
 * binned in a grid of that region, p's compared with the bins around them. */
static int ns_apart(const ns_poly *p, const ns_poly *q, double gap)
{
    double r[4] = {fmax(p->bb[0], q->bb[0]) - gap, fmax(p->bb[1], q->bb[1]) - gap, fmin(p->bb[2], q->bb[2]) + gap,
                   fmin(p->bb[3], q->bb[3]) + gap};
    if (r[0] > r[2] || r[1] > r[3] || (gap > 0 && (p->bb[0] >= q->bb[2] + gap || q->bb[0] >= p->bb[2] + gap ||
                                                   p->bb[1] >= q->bb[3] + gap || q->bb[1] >= p->bb[3] + gap)))
        return 1;
    double cell = fmax(fmax(gap, 1e-3), fmax(r[2] - r[0], r[3] - r[1]) / 256);
    int64_t nx = (int64_t)floor((r[2] - r[0]) / cell) + 1, ny = (int64_t)floor((r[3] - r[1]) / cell) + 1;
    int64_t *start = cs_calloc((size_t)(nx * ny + 1), sizeof *start), *list = NULL, total = 0;
    if (!start) return -1;
    double a[2], b[2];
    for (int pass = 0; pass < 2; ++pass) { /* count, then fill (CSR bins of q's edges) */
        for (int64_t i = 0; i < q->n + q->n2; ++i) {
            edge_of(q, i, a, b);
            if (!edge_meets(a, b, r)) continue;
            int64_t x0 = (int64_t)fmax(0, floor((fmin(a[0], b[0]) - r[0]) / cell));
            int64_t x1 = (int64_t)fmin((double)nx - 1, floor((fmax(a[0], b[0]) - r[0]) / cell));
            int64_t y0 = (int64_t)fmax(0, floor((fmin(a[1], b[1]) - r[1]) / cell));
            int64_t y1 = (int64_t)fmin((double)ny - 1, floor((fmax(a[1], b[1]) - r[1]) / cell));
            for (int64_t y = y0; y <= y1; ++y)
                for (int64_t x = x0; x <= x1; ++x) {
                    if (pass == 0) ++start[y * nx + x + 1];
                    else list[start[y * nx + x]++] = i;
                }
        }
        if (pass == 0) {
            for (int64_t c = 0; c < nx * ny; ++c) start[c + 1] += start[c];
            total = start[nx * ny];
            list = cs_malloc(sizeof *list * (size_t)(total > 0 ? total : 1));
            if (!list) {
                cs_free(start);
                return -1;
            }
        }
    }
    /* the fill advanced each bin's start to the next one's: bin c is now [start[c - 1], start[c]) */
    int ok = 1;
    double g2 = gap * gap, c0[2], c1[2];
    for (int64_t i = 0; i < p->n + p->n2 && ok; ++i) {
        edge_of(p, i, a, b);
        if (!edge_meets(a, b, r)) continue;
        int64_t x0 = (int64_t)fmax(0, floor((fmin(a[0], b[0]) - gap - r[0]) / cell));
        int64_t x1 = (int64_t)fmin((double)nx - 1, floor((fmax(a[0], b[0]) + gap - r[0]) / cell));
        int64_t y0 = (int64_t)fmax(0, floor((fmin(a[1], b[1]) - gap - r[1]) / cell));
        int64_t y1 = (int64_t)fmin((double)ny - 1, floor((fmax(a[1], b[1]) + gap - r[1]) / cell));
        for (int64_t y = y0; y <= y1 && ok; ++y)
            for (int64_t x = x0; x <= x1 && ok; ++x) {
                int64_t c = y * nx + x;
                for (int64_t k = c ? start[c - 1] : 0; k < start[c] && ok; ++k) {
                    edge_of(q, list[k], c0, c1);
                    double d2 = seg_seg2(a, b, c0, c1);
                    if (d2 < g2 || d2 == 0) ok = 0;
                }
            }
    }
    cs_free(start), cs_free(list);
    if (ok) { /* boundaries apart: one in the other's material only if a vertex is */
        if (material_in(q, p->xy[0] + p->dx, p->xy[1] + p->dy) || material_in(p, q->xy[0] + q->dx, q->xy[1] + q->dy))
            ok = 0;
    }
    return ok;
}

/* ---------------------------------------------------------------------------------- */
/* Nesting */

typedef struct ns_turn {
    double angle;    /* rad, from the beam's end to end horizontal position */
    double x0, y0;   /* lower left corner of the turned outline's box */
    double w, h;     /* its size (mm) */
    ns_mask grown;   /* cells it touches, grown by the clearance, at the box corner on a cell corner */
} ns_turn;

typedef struct ns_sheet {
    ns_mask occ;   /* cells the placed outlines touch (pad cells around the bed) */
    double uh;     /* usable height (mm): the bed less its margins, or the strip's rows so far */
    int64_t *beams, n;
} ns_sheet;

typedef struct ns_ctx {
    cs_cut_layout *l;
    double gap, res, uw, uh; /* uh INFINITY: a strip */
    int64_t pad, grow;       /* pad cells around the bed; cells the placed outlines' marks grow by */
    ns_sheet *sheets;
    int64_t nsheets;
    double *scratch;         /* one turned outline (and inner loop) */
} ns_ctx;

/* The outline, then a ring's inner loop, turned by angle. */
static void turn_points(const cs_cut_beam *b, double angle, double *out)
{
    double c = cos(angle), s = sin(angle);
    for (int64_t i = 0; i < b->npoints + b->ninner; ++i) {
        const double *p = i < b->npoints ? b->outline + 2 * i : b->inner + 2 * (i - b->npoints);
        out[2 * i] = c * p[0] - s * p[1], out[2 * i + 1] = s * p[0] + c * p[1];
    }
}

/* The raster of a beam turned by angle, its box's corner on a cell corner, grown by ctx->grow. */
static bool turn_make(ns_ctx *x, const cs_cut_beam *b, double angle, ns_turn *t)
{
    turn_points(b, angle, x->scratch);
    t->angle = angle, t->x0 = t->y0 = INFINITY;
    double x1 = -INFINITY, y1 = -INFINITY;
    for (int64_t i = 0; i < b->npoints; ++i) {
        const double *p = x->scratch + 2 * i;
        t->x0 = fmin(t->x0, p[0]), t->y0 = fmin(t->y0, p[1]), x1 = fmax(x1, p[0]), y1 = fmax(y1, p[1]);
    }
    t->w = x1 - t->x0, t->h = y1 - t->y0;
    ns_mask m;
    if (!mask_init(&m, (int64_t)ceil(t->w / x->res) + 1, (int64_t)ceil(t->h / x->res) + 1)) return false;
    bool ok = mask_polygon(&m, x->scratch, b->npoints, x->scratch + 2 * b->npoints, b->ninner, t->x0, t->y0, x->res) &&
              mask_dilate(&m, x->grow, &t->grown);
    cs_free(m.bits);
    return ok;
}

/* A new sheet (or the strip) of usable height uh. */
static bool sheet_add(ns_ctx *x, double uh)
{
    ns_sheet *s = cs_realloc(x->sheets, sizeof *s * (size_t)(x->nsheets + 1));
    if (!s) return false;
    x->sheets = s, s += x->nsheets;
    memset(s, 0, sizeof *s);
    s->uh = uh;
    s->beams = cs_malloc(sizeof *s->beams * (size_t)(x->l->nbeams > 0 ? x->l->nbeams : 1));
    if (!s->beams || !mask_init(&s->occ, (int64_t)ceil(x->uw / x->res) + 2 * x->pad + 2,
                                (int64_t)ceil(uh / x->res) + 2 * x->pad + 2)) {
        cs_free(s->beams), cs_free(s->occ.bits);
        return false;
    }
    ++x->nsheets;
    return true;
}

/* Bottom-left position of turn t on sheet s: the lowest row, then the leftmost cell, where its
 * grown raster meets no placed outline's; kept when its top edge is below *top (then leftmost). */
static bool turn_find(const ns_ctx *x, const ns_sheet *s, const ns_turn *t, double *top, double *left, double *at)
{
    int64_t nx = (int64_t)floor((x->uw - t->w) / x->res + 1e-9), ny = (int64_t)floor((s->uh - t->h) / x->res + 1e-9);
    for (int64_t iy = 0; iy <= ny; ++iy) {
        double y = x->gap + (double)iy * x->res, yt = y + t->h;
        if (yt > *top + 1e-9) return false;
        for (int64_t ix = 0; ix <= nx; ++ix) {
            double xx = x->gap + (double)ix * x->res;
            if (yt > *top - 1e-9 && xx >= *left) break;
            if (mask_hits(&s->occ, &t->grown, ix + x->pad - x->grow, iy + x->pad - x->grow)) continue;
            *top = yt, *left = xx, at[0] = xx, at[1] = y;
            return true;
        }
    }
    return false;
}

/* 1 when beam b moved by (dx, dy) stays in the bed and at least the gap from every outline placed
 * on s, 0 when not, -1 out of memory. */
static int ns_fits(const ns_ctx *x, const ns_sheet *s, const cs_cut_beam *b, double dx, double dy)
{
    ns_poly p = poly_of(b, dx, dy);
    double e = 1e-9 * (1 + x->uw);
    if (p.bb[0] < x->gap - e || p.bb[1] < x->gap - e || p.bb[2] > x->gap + x->uw + e || p.bb[3] > x->gap + s->uh + e)
        return 0;
    for (int64_t k = 0; k < s->n; ++k) {
        const cs_cut_beam *o = &x->l->beams[s->beams[k]];
        ns_poly q = poly_of(o, 0, 0);
        int r = ns_apart(&p, &q, x->gap);
        if (r <= 0) return r;
    }
    return 1;
}

/* Slide the placed beam b down (axis 1) or left (axis 0) as far as the exact clearance allows,
 * up to the raster's margin of grow + 1 cells (bisection; every accepted position is tested). */
static bool ns_slide(const ns_ctx *x, const ns_sheet *s, cs_cut_beam *b, int axis)
{
    double lo = 0, hi = fmin((double)(x->grow + 1) * x->res, b->bbox[axis] - x->gap);
    if (!(hi > 0)) return true;
    int r = ns_fits(x, s, b, axis == 0 ? -hi : 0, axis == 1 ? -hi : 0);
    if (r < 0) return false;
    if (r) lo = hi;
    for (int it = 0; it < 12 && !r; ++it) {
        double mid = 0.5 * (lo + hi);
        int f = ns_fits(x, s, b, axis == 0 ? -mid : 0, axis == 1 ? -mid : 0);
        if (f < 0) return false;
        if (f) lo = mid;
        else hi = mid;
    }
    if (lo > 0) csi_fab_move(b, 0, axis == 0 ? -lo : 0, axis == 1 ? -lo : 0);
    return true;
}

cs_status csi_fab_nest(cs_cut_layout *l, const int64_t *order, int64_t n, const double *angle, double width,
                       double height, double gap, int64_t *nsheets, cs_error *err)
{
    ns_ctx x = {.l = l, .gap = gap, .uw = width - 2 * gap, .uh = height > 0 ? height - 2 * gap : INFINITY};
    bool strip = !isfinite(x.uh);
    /* cells of 1 mm (a beam is some 10 mm wide), larger on beds over a square metre */
    x.res = strip ? fmax(1, x.uw / 1000) : fmax(1, sqrt(x.uw * x.uh) / 1000);
    x.grow = (int64_t)ceil(gap / x.res) + 2, x.pad = x.grow + 1;
    int64_t nmax = 1;
    for (int64_t k = 0; k < n; ++k) {
        const cs_cut_beam *bm = &l->beams[order[k]];
        nmax = bm->npoints + bm->ninner > nmax ? bm->npoints + bm->ninner : nmax;
    }
    /* the turns of order[k]: turns[8 k .. 8 k + nturns[k]) */
    ns_turn *turns = cs_calloc((size_t)(8 * (n > 0 ? n : 1)), sizeof *turns);
    int *nturns = cs_calloc((size_t)(n > 0 ? n : 1), sizeof *nturns);
    x.scratch = cs_malloc(sizeof(double) * 2 * (size_t)nmax);
    bool ok = turns && nturns && x.scratch;
    const char *nofit = NULL;
    /* the turns: end to end horizontal and its smallest fitting box, each by quarter turns */
    for (int64_t k = 0; k < n && ok; ++k)
        for (int i = 0; i < 8 && ok; ++i) {
            double a0 = angle[order[k]], a = (i < 4 ? 0 : a0) + 0.5 * CS_PI * (i % 4);
            if (i >= 4 && fabs(remainder(a0, 0.5 * CS_PI)) < 1e-12) break;
            ns_turn *t = &turns[8 * k + nturns[k]];
            ok = turn_make(&x, &l->beams[order[k]], a, t);
            if (!ok) break;
            bool fits = t->w <= x.uw * (1 + 1e-12) && t->h <= x.uh * (1 + 1e-12);
            if (fits) ++nturns[k];
            else cs_free(t->grown.bits), t->grown.bits = NULL;
        }
    for (int64_t k = 0; k < n && ok; ++k) {
        int64_t b = order[k];
        cs_cut_beam *bm = &l->beams[b];
        const ns_turn *tk = &turns[8 * k];
        if (!nturns[k]) { /* csi_fab_pack checked that the smallest fitting box fits: it is turn 4 or 5 */
            nofit = bm->label;
            break;
        }
        double top = INFINITY, left = INFINITY, at[2] = {0, 0}, th = 0;
        for (int i = 0; i < nturns[k]; ++i) th = fmax(th, tk[i].h);
        int64_t on = -1, turn = 0;
        for (int64_t s = 0; ok && on < 0; ++s) {
            if (s == x.nsheets && strip && s > 0) { /* no room in the strip: grow it above its marks */
                ns_sheet *st = &x.sheets[0];
                double uh = st->uh + th + gap + (double)(x.grow + 3) * x.res;
                ok = mask_rows(&st->occ, (int64_t)ceil(uh / x.res) + 2 * x.pad + 2);
                st->uh = uh, s = 0;
            } else if (s == x.nsheets) {
                ok = sheet_add(&x, strip ? th : x.uh);
            }
            for (int i = 0; ok && i < nturns[k]; ++i)
                if (turn_find(&x, &x.sheets[s], &tk[i], &top, &left, at)) on = s, turn = i;
        }
        if (!ok) break;
        ns_sheet *s = &x.sheets[on];
        const ns_turn *t = &tk[turn];
        csi_fab_move(bm, t->angle, 0, 0);
        csi_fab_move(bm, 0, at[0] - bm->bbox[0], at[1] - bm->bbox[1]);
        ok = ns_slide(&x, s, bm, 1) && ns_slide(&x, s, bm, 0) && ns_slide(&x, s, bm, 1);
        if (ok) ok = mask_polygon(&s->occ, bm->outline, bm->npoints, bm->inner, bm->ninner, gap - (double)x.pad * x.res,
                                  gap - (double)x.pad * x.res, x.res);
        bm->sheet = on, s->beams[s->n++] = b;
    }
    for (int64_t i = 0; turns && i < 8 * n; ++i) cs_free(turns[i].grown.bits);
    for (int64_t s = 0; s < x.nsheets; ++s) cs_free(x.sheets[s].occ.bits), cs_free(x.sheets[s].beams);
    int64_t ns = x.nsheets;
    cs_free(x.sheets), cs_free(turns), cs_free(nturns), cs_free(x.scratch);
    if (!ok) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (nofit) return cs_error_set(err, CS_ERR_INVALID, "layout: beam %s fits the sheet in no orientation", nofit);
    *nsheets = ns;
    return CS_OK;
}
