/* Packing the flat beams on sheets: each beam's smallest fitting bounding rectangle, then either
 * the rectangles placed by MaxRects (J. Jylänki, "A thousand ways to pack the bin", 2010) with
 * the bottom-left rule, or the outlines nested (nest.c; design note in include/cshell/fab.h). */
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fab_internal.h"

typedef struct pk_rect {
    double x, y, w, h;
} pk_rect;

typedef struct pk_sheet {
    pk_rect *free;
    int64_t n, cap;
} pk_sheet;

/* Bounding box size of the outline turned by angle (rad). */
static void pk_extent(const cs_cut_beam *b, double angle, double *w, double *h)
{
    double c = cos(angle), s = sin(angle), x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
    for (int64_t i = 0; i < b->npoints; ++i) {
        const double *p = b->outline + 2 * i;
        double x = c * p[0] - s * p[1], y = s * p[0] + c * p[1];
        x0 = fmin(x0, x), x1 = fmax(x1, x), y0 = fmin(y0, y), y1 = fmax(y1, y);
    }
    *w = x1 - x0, *h = y1 - y0;
}

static bool pk_add(pk_sheet *s, pk_rect r)
{
    if (!(r.w > 0 && r.h > 0)) return true;
    if (s->n == s->cap) {
        int64_t cap = s->cap ? 2 * s->cap : 16;
        pk_rect *f = cs_realloc(s->free, sizeof *f * (size_t)cap);
        if (!f) return false;
        s->free = f, s->cap = cap;
    }
    s->free[s->n++] = r;
    return true;
}

static bool pk_contains(const pk_rect *a, const pk_rect *b)
{
    return b->x >= a->x && b->y >= a->y && b->x + b->w <= a->x + a->w && b->y + b->h <= a->y + a->h;
}

/* Take the rectangle p out of the sheet's free rectangles (split into maximal ones, then prune). */
static bool pk_place(pk_sheet *s, pk_rect p)
{
    int64_t n = s->n;
    for (int64_t i = 0; i < n; ++i) {
        pk_rect f = s->free[i];
        if (p.x >= f.x + f.w || p.x + p.w <= f.x || p.y >= f.y + f.h || p.y + p.h <= f.y) continue;
        s->free[i].w = 0; /* removed below */
        bool ok = pk_add(s, (pk_rect){f.x, f.y, p.x - f.x, f.h}) &&
                  pk_add(s, (pk_rect){p.x + p.w, f.y, f.x + f.w - p.x - p.w, f.h}) &&
                  pk_add(s, (pk_rect){f.x, f.y, f.w, p.y - f.y}) &&
                  pk_add(s, (pk_rect){f.x, p.y + p.h, f.w, f.y + f.h - p.y - p.h});
        if (!ok) return false;
    }
    for (int64_t i = 0; i < s->n; ++i) { /* mark (w = 0) the rectangles inside another one */
        if (!(s->free[i].w > 0)) continue;
        for (int64_t j = 0; j < s->n; ++j)
            if (j != i && s->free[j].w > 0 && pk_contains(&s->free[j], &s->free[i]) &&
                (!pk_contains(&s->free[i], &s->free[j]) || j < i)) {
                s->free[i].w = 0;
                break;
            }
    }
    int64_t m = 0;
    for (int64_t i = 0; i < s->n; ++i)
        if (s->free[i].w > 0) s->free[m++] = s->free[i];
    s->n = m;
    return true;
}

/* Bottom-left position of a w x h rectangle on the sheet: lowest top edge, then leftmost. */
static bool pk_find(const pk_sheet *s, double w, double h, pk_rect *at, double *score)
{
    bool found = false;
    for (int64_t i = 0; i < s->n; ++i) {
        const pk_rect *f = &s->free[i];
        if (w > f->w || h > f->h) continue;
        double sc = (f->y + h) * 1e6 + f->x;
        if (!found || sc < *score) *at = (pk_rect){f->x, f->y, w, h}, *score = sc, found = true;
    }
    return found;
}

typedef struct pk_item {
    int64_t beam;
    double thickness; /* the grouping key: one sheet thickness per sheet */
    double w, h;
} pk_item;

/* Thinner sheets first, then the largest beams first on each (longest box, then largest area). */
static int pk_larger_first(const void *a, const void *b)
{
    const pk_item *p = a, *q = b;
    if (p->thickness != q->thickness) return p->thickness < q->thickness ? -1 : 1;
    double ka = fmax(p->w, p->h) * 1e6 + p->w * p->h, kb = fmax(q->w, q->h) * 1e6 + q->w * q->h;
    if (ka != kb) return ka > kb ? -1 : 1;
    return p->beam < q->beam ? -1 : p->beam > q->beam;
}

/* The boxes of n beams on sheets by MaxRects, largest first (items sorted), each beam already turned to
 * its smallest fitting box: sets their sheet (from 0) and placement, and *nsheets. */
static cs_status pk_boxes(cs_cut_layout *l, const pk_item *items, int64_t n, double W, double H, double g,
                          int64_t *nsheets, cs_error *err)
{
    pk_sheet *sheets = NULL;
    int64_t ns = 0;
    cs_status st = CS_OK;
    for (int64_t k = 0; k < n && st == CS_OK; ++k) {
        cs_cut_beam *bm = &l->beams[items[k].beam];
        double w = items[k].w + g, h = items[k].h + g;
        pk_rect at = {0, 0, 0, 0};
        int64_t on = -1;
        bool turn = false;
        for (int64_t s = 0; s < ns + 1 && on < 0; ++s) {
            if (s == ns) { /* a new sheet: its usable area less the right and top margins' gap */
                pk_sheet *more = cs_realloc(sheets, sizeof *more * (size_t)(ns + 1));
                if (!more) break;
                sheets = more, sheets[ns] = (pk_sheet){0};
                ++ns;
                if (!pk_add(&sheets[s], (pk_rect){g, g, W - g, H - g})) break;
            }
            double sc0 = 0, sc1 = 0;
            pk_rect a0, a1;
            bool f0 = pk_find(&sheets[s], w, h, &a0, &sc0), f1 = pk_find(&sheets[s], h, w, &a1, &sc1);
            if (f0 && (!f1 || sc0 <= sc1)) on = s, at = a0;
            else if (f1) on = s, at = a1, turn = true;
        }
        if (on < 0 || !pk_place(&sheets[on], at)) {
            st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
            break;
        }
        if (turn) csi_fab_move(bm, 0.5 * CS_PI, 0, 0);
        csi_fab_move(bm, 0, at.x - bm->bbox[0], at.y - bm->bbox[1]);
        bm->sheet = on;
    }
    for (int64_t s = 0; s < ns; ++s) cs_free(sheets[s].free);
    cs_free(sheets);
    *nsheets = ns;
    return st;
}

/* The sheets of a packing: width, height (0: a strip), gap, and which packing. */
typedef struct pk_bed {
    double width, height, gap;
    bool boxes;
} pk_bed;

/* Every group of beams of one sheet thickness (a run of the sorted items; 0, not stated, is one
 * too) laid out on sheets of its own, the groups' sheets one after the other in the items' order
 * (thinnest first): sets every beam's sheet, l->nsheets and l->sheet_thickness (one sheet of
 * thickness 0 without beams). */
static cs_status pk_groups(cs_cut_layout *l, const pk_item *items, const int64_t *order, const double *angle,
                           const pk_bed *bed, cs_error *err)
{
    cs_status st = CS_OK;
    l->nsheets = 0;
    for (int64_t k0 = 0, k1 = 1; k0 < l->nbeams && st == CS_OK; k0 = k1++) {
        while (k1 < l->nbeams && items[k1].thickness == items[k0].thickness) ++k1;
        int64_t ns = 0;
        double H = bed->height, g = bed->gap;
        if (!(H > 0) && bed->boxes) { /* a strip of boxes: as high as the group's boxes stacked */
            H = 2 * g;
            for (int64_t k = k0; k < k1; ++k) H += fmax(items[k].w, items[k].h) + g;
        }
        if (bed->boxes) st = pk_boxes(l, items + k0, k1 - k0, bed->width, H, g, &ns, err);
        else st = csi_fab_nest(l, order + k0, k1 - k0, angle, bed->width, bed->height, bed->gap, &ns, err);
        double *t = st == CS_OK ? cs_realloc(l->sheet_thickness, sizeof *t * (size_t)(l->nsheets + ns)) : NULL;
        if (st == CS_OK && !t) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        if (st != CS_OK) break;
        l->sheet_thickness = t;
        for (int64_t s = l->nsheets; s < l->nsheets + ns; ++s) t[s] = items[k0].thickness;
        for (int64_t k = k0; k < k1; ++k) l->beams[order[k]].sheet += l->nsheets;
        l->nsheets += ns;
    }
    if (st == CS_OK && l->nsheets == 0) {
        l->sheet_thickness = cs_calloc(1, sizeof *l->sheet_thickness);
        if (!l->sheet_thickness) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        l->nsheets = 1;
    }
    return st;
}

cs_status csi_fab_pack(cs_cut_layout *l, const cs_cut_def *def, cs_error *err)
{
    double g = def->gap, W = def->sheet_width, H = def->sheet_height;
    bool strip = !(H > 0), boxes = def->packing == CS_CUT_PACK_BOXES;
    size_t nb = (size_t)(l->nbeams ? l->nbeams : 1);
    pk_item *items = cs_calloc(nb, sizeof *items);
    double *angle = cs_calloc(nb, sizeof *angle);
    int64_t *order = cs_calloc(nb, sizeof *order);
    if (!items || !angle || !order) {
        cs_free(items), cs_free(angle), cs_free(order);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    double uw = W - 2 * g, uh = strip ? INFINITY : H - 2 * g;
    cs_status st = CS_OK;
    for (int64_t b = 0; b < l->nbeams && st == CS_OK; ++b) {
        cs_cut_beam *bm = &l->beams[b];
        double best = INFINITY, best_angle = 0, w0, h0, bw = INFINITY, bh = INFINITY, narrow = INFINITY, narrow_angle = 0;
        pk_extent(bm, 0, &w0, &h0);
        for (int k = 0; k < 180; ++k) { /* 1 degree steps; 90 degree turns are the packer's */
            double a = k * CS_PI / 180, w, h;
            pk_extent(bm, a, &w, &h);
            if (w * h < bw * bh) bw = w, bh = h;
            if (w < narrow) narrow = w, narrow_angle = a;
            bool fits = (w <= uw && h <= uh) || (h <= uw && w <= uh);
            /* keep the beam end to end horizontal unless another angle saves more than 0.5 % */
            if (fits && w * h < (k == 0 ? best : 0.995 * best)) best = w * h, best_angle = a;
        }
        if (!isfinite(best) && strip) { /* no bed: the strip widens to the beam at its narrowest */
            best_angle = narrow_angle, best = 0;
            uw = narrow + 1e-9 * (1 + narrow), W = uw + 2 * g; /* slack for the rounding of the turn */
        }
        if (!isfinite(best)) {
            st = cs_error_set(err, CS_ERR_INVALID,
                              "layout: beam %s (%.1f x %.1f mm, %.1f x %.1f mm at its smallest) fits the %g x %g mm "
                              "sheet in no orientation (less the %g mm margins)", bm->label, w0, h0, bw, bh, W, H, g);
            break;
        }
        double w, h;
        pk_extent(bm, best_angle, &w, &h);
        if (boxes) csi_fab_move(bm, best_angle, 0, 0);
        angle[b] = best_angle, items[b] = (pk_item){b, bm->thickness, w, h};
    }
    if (st == CS_OK) {
        qsort(items, (size_t)l->nbeams, sizeof *items, pk_larger_first);
        for (int64_t k = 0; k < l->nbeams; ++k) order[k] = items[k].beam;
        pk_bed bed = {W, strip ? 0 : H, g, boxes};
        st = pk_groups(l, items, order, angle, &bed, err);
    }
    cs_free(items), cs_free(angle), cs_free(order);
    if (st != CS_OK) return st;
    l->sheet_area = cs_calloc((size_t)l->nsheets, sizeof *l->sheet_area);
    if (!l->sheet_area) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    double right = 0, top = 0;
    for (int64_t b = 0; b < l->nbeams; ++b) {
        l->sheet_area[l->beams[b].sheet] += l->beams[b].area;
        right = fmax(right, l->beams[b].bbox[2]), top = fmax(top, l->beams[b].bbox[3]);
    }
    if (strip) l->width = right + g, l->height = top + g; /* the used strip with its margins */
    else l->width = W, l->height = H;
    return CS_OK;
}
