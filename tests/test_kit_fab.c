/* Cut pieces of a kit of parts (cshell/fab.h "Cut pieces of a kit of parts"): two rationalized
 * designs projected onto one kit, their uses as pieces (one per use, or reused from design to
 * design), each piece's cut length and hole position against the kit's part values and against the
 * element it serves (a mirrored use is the same piece turned end for end), the laid-out bars on the
 * sheets, and the errors. */
#include "test_util.h"

#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cshell/design_format.h"
#include "cshell/fab.h"
#include "cshell/io.h"
#include "cshell/kit.h"
#include "cshell/linkage_format.h"
#include "fab/fab_internal.h"

#define KIT_DATA "tests/data/kit/"

typedef struct fab_kit {
    cs_design_file *df[2];
    cs_linkage_file *lf[2];
    cs_kit_rational *r[2];
    int64_t el0[2], nel[2], nv, n;
    cs_kit_element *el;
    double *q, *qk, width[2];
    cs_kit_projection *pr;
    cs_cut_kit kit;
} fab_kit;

/* lattice_mobius20 and 35 rationalized, their elements projected onto 6 linear, 2 end, 4 angular
 * parts; qk the designs realized by the kit. */
static void fab_kit_load(fab_kit *k)
{
    static const char *const files[2] = {KIT_DATA "lattice_mobius20.json", KIT_DATA "lattice_mobius35.json"};
    memset(k, 0, sizeof *k);
    cs_error err;
    cs_kit_rational_def rd = cs_kit_rational_def_default();
    for (int i = 0; i < 2; ++i) {
        k->df[i] = cs_design_file_load(files[i], &err);
        if (!k->df[i]) fail_msg("%s", err.message);
        k->lf[i] = cs_design_file_linkage(k->df[i], &err);
        if (!k->lf[i]) fail_msg("%s", err.message);
        k->r[i] = cs_kit_rational_create(cs_linkage_file_def(k->lf[i]), &rd, &err);
        if (!k->r[i]) fail_msg("%s", err.message);
        k->el0[i] = k->n, k->nel[i] = cs_kit_rational_nelements(k->r[i]), k->width[i] = cs_design_file_beam_width(k->df[i]);
        k->n += k->nel[i], k->nv += cs_kit_rational_nvars(k->r[i]);
    }
    k->el = cs_malloc(sizeof *k->el * (size_t)k->n);
    k->q = cs_malloc(sizeof(double) * (size_t)k->nv), k->qk = cs_malloc(sizeof(double) * (size_t)k->nv);
    for (int i = 0, v0 = 0; i < 2; ++i) {
        memcpy(k->q + v0, cs_kit_rational_q0(k->r[i]), sizeof(double) * (size_t)cs_kit_rational_nvars(k->r[i]));
        for (int64_t j = 0; j < k->nel[i]; ++j)
            k->el[k->el0[i] + j] = cs_kit_rational_elements(k->r[i])[j], k->el[k->el0[i] + j].var += v0;
        v0 += (int)cs_kit_rational_nvars(k->r[i]);
    }
    cs_kit_projection_def pd = cs_kit_projection_def_default();
    pd.nparts[CS_KIT_LINEAR] = 6, pd.nparts[CS_KIT_END] = 2, pd.nparts[CS_KIT_ANGULAR] = 4;
    k->pr = cs_kit_projection_create(k->nv, k->n, k->el, &pd, &err);
    assert_non_null(k->pr);
    double P;
    assert_int_equal(cs_kit_projection_solve(k->pr, k->q, &P, &err), CS_OK);
    cs_kit_projection_apply(k->pr, k->q, k->qk);
    k->kit = (cs_cut_kit){.ndesigns = 2, .el0 = k->el0, .nel = k->nel, .el = k->el,
                          .assign = cs_kit_projection_assignment(k->pr),
                          .linear = cs_kit_projection_parts(k->pr, CS_KIT_LINEAR),
                          .end = cs_kit_projection_parts(k->pr, CS_KIT_END), .width = k->width};
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) k->kit.nparts[kind] = pd.nparts[kind];
}

static void fab_kit_free(fab_kit *k)
{
    cs_kit_projection_destroy(&k->pr);
    for (int i = 0; i < 2; ++i) {
        cs_kit_rational_destroy(&k->r[i]);
        cs_linkage_file_destroy(&k->lf[i]);
        cs_design_file_destroy(&k->df[i]);
    }
    cs_free(k->el), cs_free(k->q), cs_free(k->qk);
}

/* The pieces of k's uses (of: every element's piece, may be NULL); they must be made. */
static cs_cut_piece *fab_pieces(const fab_kit *k, cs_cut_copies copies, int64_t *np, int64_t *of)
{
    cs_error err;
    cs_cut_piece *pc = NULL;
    if (cs_cut_kit_pieces(&k->kit, copies, &pc, np, of, &err) != CS_OK) fail_msg("%s", err.message);
    return pc;
}

/* Whether the rod of element e of design i comes into its joint (the element is at the rod's end). */
static bool fab_rod_ends_there(fab_kit *k, int i, const cs_kit_element *e)
{
    cs_linkage *lk = cs_kit_rational_linkage(k->r[i]);
    for (int64_t s = 0; s < cs_linkage_nsegments(lk); ++s) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, s, &info);
        if (info.rod == e->rod && info.joint_end == e->joint) return true;
    }
    return false;
}

/* One piece per use: as many pieces as linear and end elements, each of its element's part with the
 * part's values (mm, exactly the kit's times 1000), tied to its element's design and joint; the hole
 * from the piece's end toward the rod's start is the element's first length (the realized design's,
 * to 1e-12 mm), whether the use is mirrored (the piece turned end for end) or not. */
static void kit_fab_pieces_are_the_parts(void **state)
{
    (void)state;
    fab_kit k;
    fab_kit_load(&k);
    int64_t np = 0, *of = cs_malloc(sizeof(int64_t) * (size_t)k.n);
    cs_cut_piece *pc = fab_pieces(&k, CS_CUT_COPIES_ALL, &np, of);
    int64_t cut = 0, mirrored = 0, turned_ends = 0, *used = cs_calloc((size_t)np, sizeof *used);
    const bool *m = cs_kit_projection_mirrored(k.pr);
    double worst = 0;
    for (int i = 0; i < 2; ++i)
        for (int64_t j = k.el0[i]; j < k.el0[i] + k.nel[i]; ++j) {
            const cs_kit_element *e = &k.el[j];
            if (e->kind == CS_KIT_ANGULAR) {
                assert_int_equal(of[j], -1);
                continue;
            }
            ++cut;
            assert_true(of[j] >= 0 && of[j] < np);
            const cs_cut_piece *p = &pc[of[j]];
            ++used[of[j]];
            assert_int_equal(p->kind, e->kind);
            assert_int_equal(p->part, k.kit.assign[j]);
            assert_int_equal(p->design, i);
            assert_int_equal(p->joint, e->joint);
            assert_true(p->width == 1e3 * k.width[i]);
            const double *v = cs_kit_projection_parts(k.pr, e->kind) + cs_kit_kind_size(e->kind) * p->part;
            double L, hole;
            cs_cut_piece_geometry(p, &L, &hole);
            assert_true(p->lengths[0] == 1e3 * v[0]);
            if (e->kind == CS_KIT_LINEAR) {
                assert_true(p->lengths[1] == 1e3 * v[1] && hole == p->lengths[0] && L == p->lengths[0] + p->lengths[1]);
                /* the element along the rod: (first, second) = (a, b), or (b, a) mirrored */
                double first = 1e3 * k.qk[e->var], second = 1e3 * k.qk[e->var + 1];
                double from_start = m[j] ? L - hole : hole;
                worst = fmax(worst, fmax(fabs(from_start - first), fabs(L - from_start - second)));
                mirrored += m[j];
            } else {
                assert_true(hole == 0.5 * p->width && L == p->lengths[0] + 0.5 * p->width);
                worst = fmax(worst, fabs(L - hole - 1e3 * k.qk[e->var]));
                turned_ends += fab_rod_ends_there(&k, i, e);
            }
        }
    printf("    %" PRId64 " pieces for %" PRId64 " linear and end elements (%" PRId64 " mirrored linear uses, %" PRId64
           " end pieces at a rod's end); largest length or hole distance error %.3g mm\n", np, cut, mirrored, turned_ends,
           worst);
    assert_int_equal(np, cut);
    assert_true(mirrored > 0 && turned_ends > 0); /* both orientations occur */
    if (!(worst <= 1e-12)) fail_msg("a piece's hole is %.3g mm off its element", worst);
    for (int64_t b = 0; b < np; ++b) assert_int_equal(used[b], 1);
    /* copies numbered 1.. within each part, the pieces in part order */
    for (int64_t b = 1; b < np; ++b) {
        bool same = pc[b].kind == pc[b - 1].kind && pc[b].part == pc[b - 1].part;
        assert_int_equal(pc[b].copy, same ? pc[b - 1].copy + 1 : 1);
    }
    char want[24];
    snprintf(want, sizeof want, "%" PRId64 "-%" PRId64, pc[0].design + 1, pc[0].joint);
    assert_string_equal(pc[0].hole_label, want);
    cs_free(pc), cs_free(of), cs_free(used);
    fab_kit_free(&k);
}

/* Pieces reused from design to design: per part as many as the design that uses it most; within a
 * design every piece serves one use; not tied to a joint. */
static void kit_fab_reused_pieces_cover_every_design(void **state)
{
    (void)state;
    fab_kit k;
    fab_kit_load(&k);
    int64_t np = 0, *of = cs_malloc(sizeof(int64_t) * (size_t)k.n), cut = 0;
    cs_cut_piece *pc = fab_pieces(&k, CS_CUT_COPIES_REUSE, &np, of);
    int64_t nparts = k.kit.nparts[CS_KIT_LINEAR] + k.kit.nparts[CS_KIT_END], most_sum = 0;
    for (int64_t p = 0; p < nparts; ++p) {
        cs_kit_kind kind = p < k.kit.nparts[CS_KIT_LINEAR] ? CS_KIT_LINEAR : CS_KIT_END;
        int64_t part = kind == CS_KIT_LINEAR ? p : p - k.kit.nparts[CS_KIT_LINEAR], most = 0, pieces = 0;
        for (int i = 0; i < 2; ++i) {
            int64_t n = 0;
            for (int64_t j = k.el0[i]; j < k.el0[i] + k.nel[i]; ++j) n += k.el[j].kind == kind && k.kit.assign[j] == part;
            most = n > most ? n : most;
        }
        for (int64_t b = 0; b < np; ++b) pieces += pc[b].kind == kind && pc[b].part == part;
        assert_int_equal(pieces, most);
        most_sum += most;
    }
    assert_int_equal(np, most_sum);
    for (int i = 0; i < 2; ++i) {
        int64_t *used = cs_calloc((size_t)np, sizeof *used);
        for (int64_t j = k.el0[i]; j < k.el0[i] + k.nel[i]; ++j) {
            if (k.el[j].kind == CS_KIT_ANGULAR) continue;
            ++cut;
            const cs_cut_piece *p = &pc[of[j]];
            assert_int_equal(++used[of[j]], 1);
            assert_true(p->kind == k.el[j].kind && p->part == k.kit.assign[j] && p->design == -1 && p->joint == -1);
            assert_string_equal(p->hole_label, "");
        }
        cs_free(used);
    }
    printf("    %" PRId64 " pieces reused for %" PRId64 " uses in two designs\n", np, cut);
    assert_true(np < cut);
    cs_free(pc), cs_free(of);
    fab_kit_free(&k);
}

/* The bars on the sheets: each one the piece's cut length by its width (the outline's extent along and
 * across the piece's axis, to 1e-12 mm), the hole at its distance from the start end, named after its
 * part and copy ("L3-2") with the part's name and the hole's label engraved along the bar, apart from
 * each other and from the hole, every bar inside its sheet. */
static void kit_fab_bars_on_the_sheets(void **state)
{
    (void)state;
    fab_kit k;
    fab_kit_load(&k);
    cs_error err;
    int64_t np = 0;
    cs_cut_piece *pc = fab_pieces(&k, CS_CUT_COPIES_ALL, &np, NULL);
    cs_cut_def def = cs_cut_def_default();
    def.sheet_width = 300, def.sheet_height = 200;
    cs_cut_layout l;
    if (cs_cut_build_pieces(pc, np, &def, &l, &err) != CS_OK) fail_msg("%s", err.message);
    assert_int_equal(l.nbeams, np);
    double worst = 0;
    for (int64_t b = 0; b < np; ++b) {
        const cs_cut_beam *bm = &l.beams[b];
        double L, hole;
        cs_cut_piece_geometry(&pc[b], &L, &hole);
        const double *t = bm->to_sheet;
        double o[2] = {t[2], t[5]}, ax[2] = {t[0], t[3]}, across[2] = {-t[3], t[0]};
        double lo = INFINITY, hi = -INFINITY, wlo = INFINITY, whi = -INFINITY;
        for (int64_t i = 0; i < bm->npoints; ++i) {
            double d[2] = {bm->outline[2 * i] - o[0], bm->outline[2 * i + 1] - o[1]};
            double s = d[0] * ax[0] + d[1] * ax[1], w = d[0] * across[0] + d[1] * across[1];
            lo = fmin(lo, s), hi = fmax(hi, s), wlo = fmin(wlo, w), whi = fmax(whi, w);
            assert_true(bm->outline[2 * i] >= 0 && bm->outline[2 * i] <= l.width && bm->outline[2 * i + 1] >= 0 &&
                        bm->outline[2 * i + 1] <= l.height);
        }
        double hd[2] = {bm->holes[0] - o[0], bm->holes[1] - o[1]};
        worst = fmax(worst, fmax(fabs(lo), fabs(hi - L)));
        worst = fmax(worst, fmax(fabs(wlo + 0.5 * pc[b].width), fabs(whi - 0.5 * pc[b].width)));
        worst = fmax(worst, fmax(fabs(hd[0] * ax[0] + hd[1] * ax[1] - hole), fabs(hd[0] * across[0] + hd[1] * across[1])));
        assert_true(fabs(bm->length - L) <= 1e-12 * L);
        char name[24], label[24];
        cs_cut_part_name(pc[b].kind, pc[b].part, name, sizeof name);
        snprintf(label, sizeof label, "%.10s-%d", name, (int)pc[b].copy);
        assert_string_equal(bm->label, label);
        assert_string_equal(bm->labels[0].text, name);
        assert_int_equal(bm->nlabels, 2);
        assert_string_equal(bm->labels[1].text, pc[b].hole_label);
        assert_int_equal(bm->nholes, 1);
        /* along the bar, the name, the hole's label and the hole apart and on the bar */
        double span[3][2], rh = 0.5 * def.hole_diameter;
        for (int t = 0; t < 2; ++t) {
            const cs_cut_label *lb = &bm->labels[t];
            double d[2] = {lb->at[0] - o[0], lb->at[1] - o[1]}, s = d[0] * ax[0] + d[1] * ax[1];
            double w = 0.5 * csi_fab_stroke_width(lb->text, lb->height);
            span[t][0] = s - w, span[t][1] = s + w;
            assert_true(fabs(d[0] * across[0] + d[1] * across[1]) < 1e-9);
            assert_true(fabs(fmod(fabs(lb->angle_deg - atan2(ax[1], ax[0]) * 180 / CS_PI) + 1e-9, 180)) < 1e-6);
        }
        span[2][0] = hole - rh, span[2][1] = hole + rh;
        for (int t = 0; t < 3; ++t) {
            assert_true(span[t][0] >= 0 && span[t][1] <= L);
            for (int u = t + 1; u < 3; ++u)
                if (!(span[t][1] <= span[u][0] || span[u][1] <= span[t][0]))
                    fail_msg("%s: engraving [%g, %g] and [%g, %g] mm overlap", bm->label, span[t][0], span[t][1], span[u][0],
                             span[u][1]);
        }
    }
    printf("    %" PRId64 " bars on %" PRId64 " sheets of 300 x 200 mm: largest error of the ends, sides and hole %.3g mm\n",
           np, l.nsheets, worst);
    if (!(worst <= 1e-12)) fail_msg("a bar is %.3g mm off its piece", worst);
    assert_true(l.nsheets >= 2);
    cs_cut_free(&l);
    cs_free(pc);
    fab_kit_free(&k);
}

/* Every sheet of l holds beams of its sheet_thickness alone, the thinnest sheets first. */
static void fab_one_thickness_per_sheet(const cs_cut_layout *l)
{
    assert_non_null(l->sheet_thickness);
    for (int64_t s = 1; s < l->nsheets; ++s) assert_true(l->sheet_thickness[s - 1] <= l->sheet_thickness[s]);
    for (int64_t b = 0; b < l->nbeams; ++b) {
        const cs_cut_beam *bm = &l->beams[b];
        assert_true(bm->sheet >= 0 && bm->sheet < l->nsheets);
        if (bm->thickness != l->sheet_thickness[bm->sheet])
            fail_msg("%s (%g mm) on sheet %" PRId64 " of %g mm", bm->label, bm->thickness, bm->sheet + 1,
                     l->sheet_thickness[bm->sheet]);
    }
}

/* The cut files of a sheet: the note of its one thickness (the SVG's desc, the DXF's TEXT on layer
 * NOTE), nothing when it states none. */
static void fab_check_note(const cs_cut_layout *l, int64_t sheet)
{
    char svg[64], dxf[64], note[64], want[2][128];
    snprintf(svg, sizeof svg, "/tmp/cshell_kit_fab_thick_%ld.svg", (long)getpid());
    snprintf(dxf, sizeof dxf, "/tmp/cshell_kit_fab_thick_%ld.dxf", (long)getpid());
    cs_error err;
    assert_int_equal(cs_cut_write_svg_sheet(l, sheet, NULL, svg, &err), CS_OK);
    assert_int_equal(cs_cut_write_dxf_sheet(l, sheet, NULL, dxf, &err), CS_OK);
    snprintf(note, sizeof note, "sheet thickness %.6g mm", l->sheet_thickness[sheet]);
    snprintf(want[0], sizeof want[0], "<desc id=\"sheet_thickness\">%s</desc>", note);
    snprintf(want[1], sizeof want[1], "\n1\n%s\n", note);
    char *ts = cs_read_file(svg, NULL, &err), *td = cs_read_file(dxf, NULL, &err);
    assert_non_null(ts);
    assert_non_null(td);
    if (l->sheet_thickness[sheet] > 0) {
        assert_non_null(strstr(ts, want[0]));
        assert_non_null(strstr(td, "0\nTEXT\n8\nNOTE\n"));
        assert_non_null(strstr(td, want[1]));
    } else {
        assert_null(strstr(ts, "sheet_thickness"));
        assert_null(strstr(td, "NOTE"));
    }
    cs_free(ts), cs_free(td);
    remove(svg), remove(dxf);
}

/* The sheet thickness: a piece tied to a use has its design's (m to mm), a reused one the thickest of
 * the designs using its part, none without thicknesses; the designs' 3 and 4 mm pieces on sheets of
 * their own, each sheet's cut files stating its one thickness, and nothing when none is stated. */
static void kit_fab_sheet_thickness(void **state)
{
    (void)state;
    fab_kit k;
    fab_kit_load(&k);
    cs_error err;
    double thick[2] = {0.004, 0.003};
    k.kit.thickness = thick;
    for (int c = 0; c < 2; ++c) {
        int64_t np = 0;
        cs_cut_piece *pc = fab_pieces(&k, c ? CS_CUT_COPIES_REUSE : CS_CUT_COPIES_ALL, &np, NULL);
        for (int64_t b = 0; b < np; ++b) {
            double want = 0;
            if (!c) want = 1e3 * thick[pc[b].design];
            for (int i = 0; i < 2 && c; ++i)
                for (int64_t j = k.el0[i]; j < k.el0[i] + k.nel[i]; ++j)
                    if (k.el[j].kind == pc[b].kind && k.kit.assign[j] == pc[b].part) want = fmax(want, 1e3 * thick[i]);
            assert_true(pc[b].thickness == want);
        }
        cs_cut_layout l;
        cs_cut_def def = cs_cut_def_default();
        if (cs_cut_build_pieces(pc, np, &def, &l, &err) != CS_OK) fail_msg("%s", err.message);
        for (int64_t b = 0; b < np; ++b) assert_true(l.beams[b].thickness == pc[b].thickness);
        fab_one_thickness_per_sheet(&l);
        /* the first design's 4 mm pieces after the second's 3 mm ones (reused: the parts the first
         * design uses are of its 4 mm) */
        printf("    %s: %" PRId64 " sheets, of %g to %g mm\n", c ? "reused" : "one per use", l.nsheets,
               l.sheet_thickness[0], l.sheet_thickness[l.nsheets - 1]);
        assert_true((c || l.sheet_thickness[0] == 3) && l.sheet_thickness[l.nsheets - 1] == 4);
        for (int64_t s = 0; s < l.nsheets; ++s) fab_check_note(&l, s);
        /* not stated: no note */
        for (int64_t b = 0; b < np; ++b) l.beams[b].thickness = 0;
        for (int64_t s = 0; s < l.nsheets; ++s) l.sheet_thickness[s] = 0;
        fab_check_note(&l, 0);
        cs_cut_free(&l);
        cs_free(pc);
    }
    k.kit.thickness = NULL;
    int64_t np = 0;
    cs_cut_piece *pc = fab_pieces(&k, CS_CUT_COPIES_ALL, &np, NULL);
    for (int64_t b = 0; b < np; ++b) assert_true(pc[b].thickness == 0);
    cs_free(pc);
    thick[1] = -1;
    k.kit.thickness = thick;
    assert_int_equal(cs_cut_kit_pieces(&k.kit, CS_CUT_COPIES_ALL, &pc, &np, NULL, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "design 2: the sheet thickness must be > 0"));
    fab_kit_free(&k);
}

/* Bars of lengths and widths that vary, every third of a 4 mm sheet, every third of a 3 mm one, the
 * rest of none (0), the thicknesses interleaved. */
static void fab_mixed_pieces(cs_cut_piece *pc, int64_t n)
{
    static const double thickness[3] = {4, 3, 0};
    for (int64_t i = 0; i < n; ++i)
        pc[i] = (cs_cut_piece){.kind = i % 4 ? CS_KIT_LINEAR : CS_KIT_END, .part = i, .copy = 1, .design = -1,
                               .joint = -1, .lengths = {40 + 9 * (double)(i % 7), i % 4 ? 25 + 13 * (double)(i % 5) : 0},
                               .width = 10 + 3 * (double)(i % 2), .thickness = thickness[i % 3]};
}

/* Pieces of two sheet thicknesses and of none: no sheet mixes them; each thickness's pieces lie on
 * its sheets exactly as they would laid out alone, its sheets after the thinner ones', and the sheet
 * count is the sum of the three's; with both packings, on sheets and in strips of unbounded height. */
static void kit_fab_one_thickness_per_sheet(void **state)
{
    (void)state;
    enum { N = 48 };
    cs_cut_piece pc[N], group[N];
    fab_mixed_pieces(pc, N);
    static const double order[3] = {0, 3, 4}; /* the sheets' order: thinnest first, none before */
    cs_error err;
    for (int packing = 0; packing < 2; ++packing)
        for (int strip = 0; strip < 2; ++strip) {
            cs_cut_def def = cs_cut_def_default();
            def.packing = packing ? CS_CUT_PACK_BOXES : CS_CUT_PACK_SHAPES;
            def.sheet_width = 250, def.sheet_height = strip ? 0 : 150;
            cs_cut_layout l, g;
            if (cs_cut_build_pieces(pc, N, &def, &l, &err) != CS_OK) fail_msg("%s", err.message);
            fab_one_thickness_per_sheet(&l);
            int64_t first = 0; /* the group's first sheet */
            for (int t = 0; t < 3; ++t) {
                int64_t n = 0, at[N];
                for (int64_t i = 0; i < N; ++i)
                    if (pc[i].thickness == order[t]) at[n] = i, group[n++] = pc[i];
                if (cs_cut_build_pieces(group, n, &def, &g, &err) != CS_OK) fail_msg("%s", err.message);
                for (int64_t j = 0; j < n; ++j) {
                    const cs_cut_beam *a = &l.beams[at[j]], *b = &g.beams[j];
                    assert_int_equal(a->sheet, first + b->sheet);
                    assert_int_equal(a->npoints, b->npoints);
                    assert_memory_equal(a->outline, b->outline, sizeof(double) * 2 * (size_t)a->npoints);
                    assert_memory_equal(a->holes, b->holes, sizeof(double) * 2 * (size_t)a->nholes);
                }
                for (int64_t s = 0; s < g.nsheets; ++s) {
                    assert_true(l.sheet_thickness[first + s] == order[t]);
                    assert_true(l.sheet_area[first + s] == g.sheet_area[s]);
                }
                first += g.nsheets;
                cs_cut_free(&g);
            }
            printf("    %s %s: %" PRId64 " sheets\n", packing ? "boxes" : "shapes", strip ? "in strips" : "on 250 x 150 mm",
                   l.nsheets);
            assert_int_equal(l.nsheets, first);
            assert_true(l.nsheets >= 3);
            for (int64_t s = 0; s < l.nsheets; ++s) fab_check_note(&l, s);
            cs_cut_free(&l);
        }
}

/* A sheet of two thicknesses is a bug the writers refuse, naming the sheet and beams, writing nothing:
 * against the sheet's sheet_thickness, and against its first beam without one. */
static void kit_fab_mixed_sheet_refused(void **state)
{
    (void)state;
    enum { N = 6 };
    cs_cut_piece pc[N];
    fab_mixed_pieces(pc, N);
    for (int64_t i = 0; i < N; ++i) pc[i].thickness = 3;
    cs_cut_layout l;
    cs_error err;
    cs_cut_def def = cs_cut_def_default();
    if (cs_cut_build_pieces(pc, N, &def, &l, &err) != CS_OK) fail_msg("%s", err.message);
    assert_int_equal(l.nsheets, 1);
    l.beams[4].thickness = 4;
    char path[64];
    snprintf(path, sizeof path, "/tmp/cshell_kit_fab_mixed_%ld.svg", (long)getpid());
    remove(path);
    for (int without = 0; without < 2; ++without) {
        if (without) cs_free(l.sheet_thickness), l.sheet_thickness = NULL;
        const char *want = without ? "layout: sheet 1: beam E5-1 is 4 mm thick, beam E1-1 3 mm: one sheet thickness per sheet"
                                   : "layout: sheet 1: beam E5-1 is 4 mm thick, the sheet 3 mm: one sheet thickness per sheet";
        assert_int_equal(cs_cut_write_svg_sheet(&l, 0, NULL, path, &err), CS_ERR_INVALID);
        printf("    %s\n", err.message);
        assert_string_equal(err.message, want);
        assert_int_equal(cs_cut_write_dxf_sheet(&l, 0, NULL, path, &err), CS_ERR_INVALID);
        assert_string_equal(err.message, want);
        assert_int_equal(access(path, F_OK), -1);
    }
    cs_cut_free(&l);
}

/* Bad pieces and kits: one clear error each, naming the piece. */
static void kit_fab_errors(void **state)
{
    (void)state;
    cs_error err;
    cs_cut_layout l;
    cs_cut_piece p = {.kind = CS_KIT_LINEAR, .part = 2, .copy = 4, .design = -1, .joint = -1, .lengths = {4, 5}, .width = 10};
    assert_int_equal(cs_cut_build_pieces(&p, 1, NULL, &l, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "L3-4"));
    p.lengths[0] = 40, p.lengths[1] = 50;
    cs_cut_def def = cs_cut_def_default();
    def.hole_diameter = 12;
    assert_int_equal(cs_cut_build_pieces(&p, 1, &def, &l, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    def.hole_diameter = 3, def.sheet_width = 50, def.sheet_height = 50;
    assert_int_equal(cs_cut_build_pieces(&p, 1, &def, &l, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "L3-4"));
    p.kind = CS_KIT_END, p.lengths[0] = -1;
    assert_int_equal(cs_cut_build_pieces(&p, 1, NULL, &l, &err), CS_ERR_INVALID);
    assert_non_null(strstr(err.message, "E3-4"));
    /* a kit whose element names a part that is not there */
    fab_kit k;
    fab_kit_load(&k);
    int64_t *assign = cs_malloc(sizeof(int64_t) * (size_t)k.n);
    memcpy(assign, k.kit.assign, sizeof(int64_t) * (size_t)k.n);
    assign[k.el0[1] + 1] = 6;
    cs_cut_kit bad = k.kit;
    bad.assign = assign;
    cs_cut_piece *pc = NULL;
    int64_t np = 0;
    assert_int_equal(cs_cut_kit_pieces(&bad, CS_CUT_COPIES_ALL, &pc, &np, NULL, &err), CS_ERR_INVALID);
    printf("    %s\n", err.message);
    assert_non_null(strstr(err.message, "design 2, element 1"));
    assert_null(pc);
    cs_free(assign);
    fab_kit_free(&k);
}

int test_kit_fab_run(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(kit_fab_pieces_are_the_parts),
        cmocka_unit_test(kit_fab_reused_pieces_cover_every_design),
        cmocka_unit_test(kit_fab_bars_on_the_sheets),
        cmocka_unit_test(kit_fab_sheet_thickness),
        cmocka_unit_test(kit_fab_one_thickness_per_sheet),
        cmocka_unit_test(kit_fab_mixed_sheet_refused),
        cmocka_unit_test(kit_fab_errors),
    };
    return cmocka_run_group_tests_name("kit_fab", tests, NULL, NULL);
}
