/* Cut pieces of a kit of parts: one straight bar per use of a linear or end part (or per part
 * reuse across designs), laid out, packed and written like a design's flat beams (design note
 * "Cut pieces of a kit of parts" in include/cshell/fab.h; thesis chapter 5, docs/kit.md). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fab_internal.h"

void cs_cut_part_name(cs_kit_kind kind, int64_t part, char *buf, size_t n)
{
    static const char letter[CS_KIT_NKINDS] = {'L', 'E', 'C'};
    CS_ASSERT(kind >= 0 && kind < CS_KIT_NKINDS && buf && n > 0);
    snprintf(buf, n, "%c%" PRId64, letter[kind], part + 1);
}

void cs_cut_piece_geometry(const cs_cut_piece *p, double *length, double *hole)
{
    CS_ASSERT(p && length && hole);
    if (p->kind == CS_KIT_END) {
        /* the bar goes on past its joint by half a width, enclosing the hole (fab.h design note) */
        *length = p->lengths[0] + 0.5 * p->width, *hole = 0.5 * p->width;
    } else {
        *length = p->lengths[0] + p->lengths[1], *hole = p->lengths[0];
    }
}

/* Index of an element's part among the cut parts (linear parts, then end parts), -1 for a corner. */
static int64_t pc_part(const cs_cut_kit *kit, int64_t j)
{
    const cs_kit_element *e = &kit->el[j];
    if (e->kind == CS_KIT_ANGULAR) return -1;
    return kit->assign[j] + (e->kind == CS_KIT_END ? kit->nparts[CS_KIT_LINEAR] : 0);
}

static cs_status pc_check_kit(const cs_cut_kit *kit, cs_error *err)
{
    if (!kit || kit->ndesigns < 1 || !kit->el0 || !kit->nel || !kit->assign || !kit->width)
        return cs_error_set(err, CS_ERR_INVALID, "kit pieces: no designs");
    if ((kit->nparts[CS_KIT_LINEAR] > 0 && !kit->linear) || (kit->nparts[CS_KIT_END] > 0 && !kit->end))
        return cs_error_set(err, CS_ERR_INVALID, "kit pieces: no part values");
    for (int64_t k = 0; k < kit->ndesigns; ++k) {
        if (!(kit->width[k] > 0) || !isfinite(kit->width[k]))
            return cs_error_set(err, CS_ERR_INVALID, "kit pieces: design %" PRId64 ": the beam width must be > 0, got %g m",
                                k + 1, kit->width[k]);
        if (kit->thickness && (!(kit->thickness[k] > 0) || !isfinite(kit->thickness[k])))
            return cs_error_set(err, CS_ERR_INVALID, "kit pieces: design %" PRId64 ": the sheet thickness must be > 0, "
                                "got %g m", k + 1, kit->thickness[k]);
        if (kit->nel[k] > 0 && !kit->el) return cs_error_set(err, CS_ERR_INVALID, "kit pieces: no elements");
        for (int64_t j = kit->el0[k]; j < kit->el0[k] + kit->nel[k]; ++j) {
            cs_kit_kind kind = kit->el[j].kind;
            if (kind == CS_KIT_ANGULAR) continue;
            if (kit->assign[j] < 0 || kit->assign[j] >= kit->nparts[kind])
                return cs_error_set(err, CS_ERR_INVALID, "kit pieces: design %" PRId64 ", element %" PRId64 ": part %" PRId64
                                    " of %" PRId64, k + 1, j - kit->el0[k], kit->assign[j], kit->nparts[kind]);
        }
    }
    return CS_OK;
}

cs_status cs_cut_kit_pieces(const cs_cut_kit *kit, cs_cut_copies copies, cs_cut_piece **pieces_out, int64_t *npieces,
                            int64_t *piece_of, cs_error *err)
{
    CS_ASSERT(pieces_out && npieces);
    *pieces_out = NULL, *npieces = 0;
    cs_status st = pc_check_kit(kit, err);
    if (st != CS_OK) return st;
    if (copies != CS_CUT_COPIES_ALL && copies != CS_CUT_COPIES_REUSE)
        return cs_error_set(err, CS_ERR_INVALID, "kit pieces: unknown copies %d (all or reuse)", (int)copies);
    int64_t nl = kit->nparts[CS_KIT_LINEAR], np = nl + kit->nparts[CS_KIT_END], nd = kit->ndesigns;
    size_t cells = (size_t)((np + 1) * nd);
    int64_t *count = cs_calloc(cells, sizeof *count), *first = cs_calloc((size_t)np + 1, sizeof *first);
    int64_t *next = cs_calloc((size_t)np + 1, sizeof *next);
    double *wmax = cs_calloc((size_t)np + 1, sizeof *wmax), *tmax = cs_calloc((size_t)np + 1, sizeof *tmax);
    cs_cut_piece *pc = NULL;
    if (!count || !first || !next || !wmax || !tmax) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (int64_t k = 0; k < nd && st == CS_OK; ++k)
        for (int64_t j = kit->el0[k]; j < kit->el0[k] + kit->nel[k]; ++j) {
            int64_t p = pc_part(kit, j);
            if (p < 0) continue;
            ++count[p * nd + k];
            wmax[p] = fmax(wmax[p], 1e3 * kit->width[k]);
            if (kit->thickness) tmax[p] = fmax(tmax[p], 1e3 * kit->thickness[k]);
        }
    /* pieces per part: every use (all), or the most uses of one design (reuse) */
    int64_t total = 0;
    for (int64_t p = 0; p < np && st == CS_OK; ++p) {
        int64_t c = 0;
        for (int64_t k = 0; k < nd; ++k)
            c = copies == CS_CUT_COPIES_ALL ? c + count[p * nd + k] : (count[p * nd + k] > c ? count[p * nd + k] : c);
        first[p] = total, total += c;
    }
    first[np] = total;
    if (st == CS_OK) {
        pc = cs_calloc((size_t)(total ? total : 1), sizeof *pc);
        if (!pc) st = cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int64_t p = 0; p < np && st == CS_OK; ++p)
        for (int64_t i = first[p]; i < first[p + 1]; ++i) {
            cs_cut_piece *c = &pc[i];
            bool end = p >= nl;
            c->kind = end ? CS_KIT_END : CS_KIT_LINEAR, c->part = end ? p - nl : p, c->copy = i - first[p] + 1;
            c->design = c->joint = -1, c->width = wmax[p], c->thickness = tmax[p];
            if (end) c->lengths[0] = 1e3 * kit->end[c->part];
            else c->lengths[0] = 1e3 * kit->linear[2 * c->part], c->lengths[1] = 1e3 * kit->linear[2 * c->part + 1];
        }
    for (int64_t k = 0; k < nd && st == CS_OK; ++k) {
        if (copies == CS_CUT_COPIES_REUSE) memset(next, 0, sizeof *next * (size_t)np); /* each design from copy 1 */
        for (int64_t j = kit->el0[k]; j < kit->el0[k] + kit->nel[k]; ++j) {
            int64_t p = pc_part(kit, j), i = p < 0 ? -1 : first[p] + next[p]++;
            if (piece_of) piece_of[j] = i;
            if (i < 0 || copies != CS_CUT_COPIES_ALL) continue;
            /* tied to this use: its design, joint, width and sheet thickness */
            cs_cut_piece *c = &pc[i];
            c->design = k, c->joint = kit->el[j].joint, c->width = 1e3 * kit->width[k];
            c->thickness = kit->thickness ? 1e3 * kit->thickness[k] : 0;
            if (nd > 1) snprintf(c->hole_label, sizeof c->hole_label, "%" PRId64 "-%" PRId64, k + 1, c->joint);
            else snprintf(c->hole_label, sizeof c->hole_label, "%" PRId64, c->joint);
        }
    }
    cs_free(count), cs_free(first), cs_free(next), cs_free(wmax), cs_free(tmax);
    if (st != CS_OK) {
        cs_free(pc);
        return st;
    }
    *pieces_out = pc, *npieces = total;
    return CS_OK;
}

/* Outline points of a piece at max_step (at most: a plain bar has 4): both sides, the square caps. */
static double pc_points(double length, double max_step)
{
    return 2 * (length / max_step + 2) + 4;
}

static cs_status pc_check_pieces(const cs_cut_piece *pieces, int64_t n, const cs_cut_def *def, cs_error *err)
{
    double wmin = INFINITY, total = 0;
    for (int64_t b = 0; b < n; ++b) {
        const cs_cut_piece *p = &pieces[b];
        char name[24];
        cs_cut_part_name(p->kind == CS_KIT_END ? CS_KIT_END : CS_KIT_LINEAR, p->part, name, sizeof name);
        bool lengths = p->kind == CS_KIT_END ? p->lengths[0] > 0 && isfinite(p->lengths[0])
                                             : p->lengths[0] > 0 && p->lengths[1] > 0 && isfinite(p->lengths[0] + p->lengths[1]);
        if ((p->kind != CS_KIT_LINEAR && p->kind != CS_KIT_END) || !lengths || !(p->width > 0) || !isfinite(p->width))
            return cs_error_set(err, CS_ERR_INVALID, "kit pieces: piece %s-%" PRId64 ": lengths and width must be finite "
                                "and > 0 (a linear or end part)", name, p->copy);
        if (!(p->thickness >= 0) || !isfinite(p->thickness))
            return cs_error_set(err, CS_ERR_INVALID, "kit pieces: piece %s-%" PRId64 ": the sheet thickness must be "
                                "finite and >= 0 (0: not stated)", name, p->copy);
        double L, hole;
        cs_cut_piece_geometry(p, &L, &hole);
        if (!(L > p->width))
            return cs_error_set(err, CS_ERR_INVALID, "kit pieces: piece %s-%" PRId64 " is %.4g mm long, not longer than "
                                "its width (%.4g mm)", name, p->copy, L, p->width);
        double np = pc_points(L, def->max_step);
        if (!(np <= CS_CUT_MAX_BEAM_POINTS))
            return cs_error_set(err, CS_ERR_INVALID, "kit pieces: piece %s-%" PRId64 " is %.4g mm long: its outline would "
                                "need %.3g points at %g mm steps (at most %d)", name, p->copy, L, np, def->max_step,
                                CS_CUT_MAX_BEAM_POINTS);
        total += np, wmin = fmin(wmin, p->width);
    }
    if (!(total <= CS_CUT_MAX_POINTS))
        return cs_error_set(err, CS_ERR_INVALID, "kit pieces: the outlines would need %.3g points at %g mm steps (at "
                            "most %d)", total, def->max_step, CS_CUT_MAX_POINTS);
    /* the hole and the widening against the narrowest bar */
    return cs_cut_def_check(def, n > 0 ? 1e-3 * wmin : 1, NULL, err);
}

/* The labels of a piece in its own frame (hole at x = hole, radius rh, bar from 0 to L): the hole's
 * label beside it on the longer side, the part's name in the middle of what that side has left
 * (of the other side when too little is left), so that neither covers the other nor the hole. */
static void pc_labels(cs_cut_beam *bm, double L, double hole, double rh)
{
    bool after = L - hole >= hole;
    double sg = after ? 1 : -1, edge = hole + sg * rh, end = after ? L : 0;
    if (bm->nlabels > 1) {
        cs_cut_label *h = &bm->labels[1];
        double wh = csi_fab_stroke_width(h->text, h->height);
        h->at[0] = hole + sg * (rh + 0.5 * h->height + 0.5 * wh), h->at[1] = 0, h->angle_deg = 0;
        edge = h->at[0] + sg * (0.5 * wh + 0.5 * h->height);
    }
    cs_cut_label *n = &bm->labels[0];
    double wn = csi_fab_stroke_width(n->text, n->height);
    double at = fabs(end - edge) >= wn + n->height ? 0.5 * (edge + end) : after ? 0.5 * (hole - rh) : 0.5 * (hole + rh + L);
    n->at[0] = bm->label_at[0] = at, n->at[1] = bm->label_at[1] = 0, n->angle_deg = bm->label_angle_deg = 0;
}

/* Beam b of the layout: piece p along x from its start end (its own frame, fab.h design note). */
static cs_status pc_beam(const cs_cut_piece *p, int64_t b, const cs_cut_def *def, cs_cut_beam *bm, cs_error *err)
{
    double L, hole, h = 0.5 * p->width;
    cs_cut_piece_geometry(p, &L, &hole);
    char name[24];
    cs_cut_part_name(p->kind, p->part, name, sizeof name);
    bm->curve = b, bm->family = p->kind == CS_KIT_END ? 1 : 0, bm->number = p->copy;
    snprintf(bm->label, sizeof bm->label, "%.10s-%d", name, (int)p->copy); /* copies < 2^31: CS_CUT_MAX_POINTS bounds the pieces */
    bm->to_sheet[0] = bm->to_sheet[4] = 1;
    /* the centreline stops half a width short of both ends: the square caps bring the bar to L;
     * sampled at max_step only where the widening varies along it (a plain bar is a rectangle) */
    int64_t steps = def->widen > 0 ? (int64_t)ceil((L - 2 * h) / def->max_step) : 1;
    if (steps < 1) steps = 1;
    double *line = cs_malloc(sizeof(double) * 2 * (size_t)(steps + 1));
    bm->holes = cs_malloc(sizeof(double) * 2), bm->joint_flat = cs_malloc(sizeof(double) * 2);
    bm->joint_s = cs_malloc(sizeof(double)), bm->joint_id = cs_malloc(sizeof(int64_t));
    bm->center = cs_malloc(sizeof(double) * 4);
    if (!line || !bm->holes || !bm->joint_flat || !bm->joint_s || !bm->joint_id || !bm->center) {
        cs_free(line);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int64_t i = 0; i <= steps; ++i)
        line[2 * i] = i == steps ? L - h : h + (L - 2 * h) * (double)i / (double)steps, line[2 * i + 1] = 0;
    bm->njoints = 1, bm->nholes = def->hole_diameter > 0 ? 1 : 0;
    bm->joint_id[0] = p->joint, bm->joint_s[0] = hole;
    bm->holes[0] = bm->joint_flat[0] = hole, bm->holes[1] = bm->joint_flat[1] = 0;
    bm->ncenter = 2, bm->center[0] = bm->center[1] = bm->center[3] = 0, bm->center[2] = L;
    double js = hole - h;
    const char *text[1] = {p->hole_label};
    cs_status st = csi_fab_outline(def, h, line, steps + 1, &js, 1, text, bm, err);
    cs_free(line);
    if (st != CS_OK) return st;
    bm->length = L, bm->self_intersecting = false, bm->thickness = p->thickness;
    snprintf(bm->labels[0].text, sizeof bm->labels[0].text, "%.10s", name); /* the part, not the copy */
    pc_labels(bm, L, hole, 0.5 * def->hole_diameter);
    return CS_OK;
}

cs_status cs_cut_build_pieces(const cs_cut_piece *pieces, int64_t n, const cs_cut_def *def_in, cs_cut_layout *out,
                              cs_error *err)
{
    cs_error scratch; /* err may be NULL: the steps below report their status in it */
    if (!err) err = &scratch;
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "kit pieces: NULL output");
    memset(out, 0, sizeof *out);
    if (n < 0 || (n > 0 && !pieces)) return cs_error_set(err, CS_ERR_INVALID, "kit pieces: no pieces");
    cs_cut_def def = def_in ? *def_in : cs_cut_def_default();
    def.square_ends = true;
    cs_status st = pc_check_pieces(pieces, n, &def, err);
    if (st != CS_OK) return st;
    out->beams = cs_calloc((size_t)(n ? n : 1), sizeof *out->beams);
    if (!out->beams) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    out->nbeams = n, out->hole_diameter = def.hole_diameter;
    for (int64_t b = 0; b < n && st == CS_OK; ++b) st = pc_beam(&pieces[b], b, &def, &out->beams[b], err);
    if (st == CS_OK) st = csi_fab_pack(out, &def, err);
    if (st != CS_OK) cs_cut_free(out);
    return st;
}
