/* The fabrication outputs of `cshell kit` (kit_fab.h): the kit's straight pieces laid out by the
 * library (cs_cut_kit_pieces, cs_cut_build_pieces; design note in cshell/fab.h), the cut sheets,
 * the parts list and the designs' assembly lists (docs/formats.md "Kit pieces"). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "kit_fab.h"

struct cs_cli_kit_fab {
    cs_cli_kit_fab_args a;
    int nd;
    cs_cli_kit_fab_design d[CS_CLI_KIT_MAX_DESIGNS];
    int64_t nel[CS_CLI_KIT_MAX_DESIGNS];
    const cs_kit_projection *pr;
    const cs_kit_element *el;
    cs_cut_piece *pieces;
    int64_t npieces;
    int64_t *piece_of; /* per element */
    cs_cut_layout layout;
    char files[CS_CLI_KIT_MAX_FAB_FILES][40];
    const char *names[CS_CLI_KIT_MAX_FAB_FILES + 1];
};

static const char *const kind_names[CS_KIT_NKINDS] = {"linear", "end", "angular"};

cs_cli_kit_fab_args cs_cli_kit_fab_args_default(void)
{
    return (cs_cli_kit_fab_args){.cut = cs_cut_def_default(), .copies = CS_CUT_COPIES_ALL, .given = false};
}

bool cs_cli_kit_fab_option(cs_cli_kit_fab_args *a, const char *name, const char *v)
{
    a->given = true;
    cs_cut_def *c = &a->cut;
    if (!strcmp(name, "sheet")) return cs_cli_sheet("kit", v, c);
    if (!strcmp(name, "sheet-width")) {
        c->sheet_height = 0;
        return cs_cli_positive("kit", name, v, &c->sheet_width);
    }
    if (!strcmp(name, "gap")) return cs_cli_number("kit", name, v, 0, INFINITY, false, &c->gap);
    if (!strcmp(name, "hole-diameter")) return cs_cli_number("kit", name, v, 0, INFINITY, false, &c->hole_diameter);
    if (!strcmp(name, "packing")) {
        if (!strcmp(v, "shapes")) c->packing = CS_CUT_PACK_SHAPES;
        else if (!strcmp(v, "boxes")) c->packing = CS_CUT_PACK_BOXES;
        else return cs_cli_usage_error("kit", "option '--packing': '%s' is neither shapes nor boxes", v) == CS_EXIT_OK;
        return true;
    }
    CS_ASSERT(!strcmp(name, "pieces"));
    if (!strcmp(v, "all")) a->copies = CS_CUT_COPIES_ALL;
    else if (!strcmp(v, "reuse")) a->copies = CS_CUT_COPIES_REUSE;
    else return cs_cli_usage_error("kit", "option '--pieces': '%s' is neither all nor reuse", v) == CS_EXIT_OK;
    return true;
}

cs_cli_kit_fab_design cs_cli_kit_fab_shell(const char *file, const cs_design_file *df, cs_kit_rational *r, int64_t el0)
{
    return (cs_cli_kit_fab_design){.file = file, .width = cs_design_file_beam_width(df),
                                   .thickness = cs_design_file_beam_thickness(df),
                                   .nrods = cs_design_file_def(df)->ncurves, .family = cs_design_file_families(df),
                                   .r = r, .el0 = el0};
}

cs_cli_kit_fab_design cs_cli_kit_fab_grid(const char *file, const cs_ortho_file *of, cs_kit_rational *r, int64_t el0)
{
    cs_kit_ortho_def def = cs_ortho_file_def(of);
    return (cs_cli_kit_fab_design){.file = file, .width = cs_ortho_file_lamella_height(of),
                                   .thickness = cs_ortho_file_lamella_thickness(of), .nrods = def.nu + def.nv,
                                   .split = def.nv, .r = r, .el0 = el0};
}

/* The family of rod (0: A, 1: B). */
static int rod_family(const cs_cli_kit_fab_design *d, int64_t rod)
{
    return d->family ? d->family[rod] : rod >= d->split;
}

cs_status cs_cli_kit_fab_check(const cs_cli_kit_fab_args *a, int nd, const cs_cli_kit_fab_design *d, cs_error *err)
{
    int narrow = 0;
    for (int i = 1; i < nd; ++i)
        if (d[i].width < d[narrow].width) narrow = i;
    const char *field = NULL;
    if (cs_cut_def_check(&a->cut, d[narrow].width, &field, err) == CS_OK) return CS_OK;
    char msg[sizeof err->message];
    snprintf(msg, sizeof msg, "%s", err->message);
    char option[32] = "cut pieces";
    if (field) { /* the member's name as its option's */
        snprintf(option, sizeof option, "--%s", field);
        for (char *c = option; *c; ++c) *c = *c == '_' ? '-' : *c;
    }
    if (field && !strcmp(field, "hole_diameter")) /* the narrowest beam's design */
        return cs_error_set(err, CS_ERR_INVALID, "%s: %s: %s", option, d[narrow].file, msg);
    return cs_error_set(err, CS_ERR_INVALID, "%s: %s", option, msg);
}

cs_atomic_dir *cs_cli_kit_fab_outputs(const cs_cli_kit_fab_args *a, const char *dir, int nd,
                                      const cs_cli_kit_fab_design *d, const cs_kit_projection *pr,
                                      const cs_kit_element *el, bool optimized, cs_cli_kit_names *names,
                                      void (*json)(const void *ctx, cs_atomic_file *f, cs_error *err),
                                      const void *ctx, cs_cli_kit_fab **fab, cs_error *err)
{
    *fab = cs_cli_kit_fab_create(a, nd, d, pr, el, err);
    cs_atomic_dir *out = *fab ? cs_cli_kit_outputs(dir, nd, optimized ? "report.json" : NULL,
                                                   optimized ? "history.csv" : NULL, cs_cli_kit_fab_names(*fab),
                                                   names, json, ctx, err)
                              : NULL;
    if (!out) cs_cli_kit_fab_destroy(fab);
    return out;
}

void cs_cli_kit_fab_destroy(cs_cli_kit_fab **pf)
{
    cs_cli_kit_fab *f = pf ? *pf : NULL;
    if (!f) return;
    cs_free(f->pieces), cs_free(f->piece_of);
    cs_cut_free(&f->layout);
    cs_free(f);
    *pf = NULL;
}

static void fab_names(cs_cli_kit_fab *f)
{
    int n = 0;
    for (int64_t s = 0; s < f->layout.nsheets; ++s)
        for (int k = 0; k < 2; ++k)
            snprintf(f->files[n], sizeof f->files[n], "parts_sheet_%d.%s", (int)s + 1, k ? "dxf" : "svg"), ++n;
    snprintf(f->files[n++], sizeof f->files[0], "parts.csv");
    for (int i = 0; i < f->nd; ++i) snprintf(f->files[n++], sizeof f->files[0], "assembly_design%d.csv", i + 1);
    for (int k = 0; k < n; ++k) f->names[k] = f->files[k];
    f->names[n] = NULL;
}

cs_cli_kit_fab *cs_cli_kit_fab_create(const cs_cli_kit_fab_args *a, int nd, const cs_cli_kit_fab_design *d,
                                      const cs_kit_projection *pr, const cs_kit_element *el, cs_error *err)
{
    CS_ASSERT(a && d && pr && el && nd >= 1 && nd <= CS_CLI_KIT_MAX_DESIGNS);
    cs_cli_kit_fab *f = cs_calloc(1, sizeof *f);
    if (!f) {
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    f->a = *a, f->nd = nd, f->pr = pr, f->el = el;
    int64_t el0[CS_CLI_KIT_MAX_DESIGNS], total = 0;
    double width[CS_CLI_KIT_MAX_DESIGNS], thickness[CS_CLI_KIT_MAX_DESIGNS];
    for (int i = 0; i < nd; ++i) {
        f->d[i] = d[i], el0[i] = d[i].el0, f->nel[i] = cs_kit_rational_nelements(d[i].r);
        width[i] = d[i].width, thickness[i] = d[i].thickness;
        total = d[i].el0 + f->nel[i] > total ? d[i].el0 + f->nel[i] : total;
    }
    cs_cut_kit kit = {.ndesigns = nd, .el0 = el0, .nel = f->nel, .el = el, .assign = cs_kit_projection_assignment(pr),
                      .linear = cs_kit_projection_parts(pr, CS_KIT_LINEAR), .end = cs_kit_projection_parts(pr, CS_KIT_END),
                      .width = width, .thickness = thickness};
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) kit.nparts[kind] = cs_kit_projection_nparts(pr, (cs_kit_kind)kind);
    f->piece_of = cs_malloc(sizeof(int64_t) * (size_t)(total + 1));
    cs_status st = f->piece_of ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (st == CS_OK) st = cs_cut_kit_pieces(&kit, a->copies, &f->pieces, &f->npieces, f->piece_of, err);
    if (st == CS_OK) st = cs_cut_build_pieces(f->pieces, f->npieces, &a->cut, &f->layout, err);
    if (st == CS_OK && f->layout.nsheets > CS_CLI_KIT_MAX_SHEETS)
        st = cs_error_set(err, CS_ERR_INVALID, "kit pieces: %" PRId64 " sheets of %g x %g mm (at most %d): a larger --sheet",
                          f->layout.nsheets, a->cut.sheet_width, a->cut.sheet_height, CS_CLI_KIT_MAX_SHEETS);
    if (st != CS_OK) {
        cs_cli_kit_fab_destroy(&f);
        return NULL;
    }
    fab_names(f);
    return f;
}

const char *const *cs_cli_kit_fab_names(const cs_cli_kit_fab *f) { return f->names; }

/* Uses of part p of a kind in design i. */
static int64_t design_uses(const cs_cli_kit_fab *f, int i, cs_kit_kind kind, int64_t p)
{
    const int64_t *c = cs_kit_projection_assignment(f->pr);
    int64_t n = 0;
    for (int64_t j = f->d[i].el0; j < f->d[i].el0 + f->nel[i]; ++j) n += f->el[j].kind == kind && c[j] == p;
    return n;
}

/* Connectors to make of angular part p: every use, or the most uses of one design (--pieces reuse). */
static int64_t connectors(const cs_cli_kit_fab *f, int64_t p)
{
    int64_t uses = 0, most = 0;
    for (int i = 0; i < f->nd; ++i) {
        int64_t u = design_uses(f, i, CS_KIT_ANGULAR, p);
        uses += u, most = u > most ? u : most;
    }
    return f->a.copies == CS_CUT_COPIES_ALL ? uses : most;
}

/* parts.csv: every part with its dimensions, its uses per design and in all, and the pieces to make
 * (the connectors for angular parts). */
static cs_status write_parts(const cs_cli_kit_fab *f, const char *path, cs_error *err)
{
    cs_atomic_file *af = cs_atomic_open(path, err);
    if (!af) return err->status;
    cs_atomic_printf(af, err, "part,kind,a_mm,b_mm,angle_deg,cut_length_mm,hole_mm,width_mm,thickness_mm");
    for (int i = 0; i < f->nd; ++i) cs_atomic_printf(af, err, ",design_%d", i + 1);
    cs_atomic_printf(af, err, ",uses,pieces\n");
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) {
        const double *v = cs_kit_projection_parts(f->pr, (cs_kit_kind)kind);
        int size = cs_kit_kind_size((cs_kit_kind)kind);
        for (int64_t p = 0; p < cs_kit_projection_nparts(f->pr, (cs_kit_kind)kind); ++p) {
            char name[24];
            cs_cut_part_name((cs_kit_kind)kind, p, name, sizeof name);
            cs_atomic_printf(af, err, "%s,%s,", name, kind_names[kind]);
            if (kind == CS_KIT_ANGULAR) {
                cs_atomic_printf(af, err, ",,%.17g,,,,", v[p] * 180 / CS_PI);
            } else {
                /* the widest of its pieces (designs of other widths cut narrower ones), from the
                 * thickest sheet (designs of other thicknesses cut theirs from thinner ones) */
                cs_cut_piece piece = {.kind = (cs_kit_kind)kind, .lengths = {1e3 * v[size * p], size > 1 ? 1e3 * v[size * p + 1] : 0}};
                for (int64_t b = 0; b < f->npieces; ++b)
                    if (f->pieces[b].kind == (cs_kit_kind)kind && f->pieces[b].part == p)
                        piece.width = fmax(piece.width, f->pieces[b].width),
                        piece.thickness = fmax(piece.thickness, f->pieces[b].thickness);
                double L, hole;
                cs_cut_piece_geometry(&piece, &L, &hole);
                cs_atomic_printf(af, err, "%.17g,", piece.lengths[0]);
                if (size > 1) cs_atomic_printf(af, err, "%.17g", piece.lengths[1]);
                if (piece.width > 0) cs_atomic_printf(af, err, ",,%.17g,%.17g,%.17g,", L, hole, piece.width);
                else cs_atomic_printf(af, err, ",,,,,");
                if (piece.thickness > 0) cs_atomic_printf(af, err, "%.17g", piece.thickness);
            }
            int64_t uses = 0, pieces = 0;
            for (int i = 0; i < f->nd; ++i) {
                int64_t n = design_uses(f, i, (cs_kit_kind)kind, p);
                cs_atomic_printf(af, err, ",%" PRId64, n);
                uses += n;
            }
            for (int64_t b = 0; b < f->npieces; ++b) pieces += f->pieces[b].kind == (cs_kit_kind)kind && f->pieces[b].part == p;
            if (kind == CS_KIT_ANGULAR) pieces = connectors(f, p);
            cs_atomic_printf(af, err, ",%" PRId64 ",%" PRId64 "\n", uses, pieces);
        }
    }
    return cs_atomic_commit(&af, err);
}

/* The corner of segment s (its angular element's corner, -1 none): ",SEGMENT,PART,ANGLE" (empty
 * fields without a corner), the signed turning angle the part gives as used (mirrored: the other way). */
static void corner_fields(const cs_cli_kit_fab *f, cs_atomic_file *af, cs_error *err, const int64_t *seg_angular,
                          int64_t s)
{
    int64_t j = s >= 0 ? seg_angular[s] : -1;
    if (j < 0) {
        cs_atomic_printf(af, err, ",,,");
        return;
    }
    int64_t p = cs_kit_projection_assignment(f->pr)[j];
    double theta = cs_kit_projection_parts(f->pr, CS_KIT_ANGULAR)[p] * (cs_kit_projection_mirrored(f->pr)[j] ? -1 : 1);
    char name[24];
    cs_cut_part_name(CS_KIT_ANGULAR, p, name, sizeof name);
    cs_atomic_printf(af, err, ",%" PRId64 ",%s,%.17g", s, name, theta * 180 / CS_PI);
}

/* assembly_designK.csv: design i's linear and end elements along their rods. */
static cs_status write_assembly(const cs_cli_kit_fab *f, int i, const char *path, cs_error *err)
{
    const cs_cli_kit_fab_design *d = &f->d[i];
    cs_linkage *lk = cs_kit_rational_linkage(d->r);
    int64_t ns = cs_linkage_nsegments(lk), nc = d->nrods;
    int64_t *seg_angular = cs_malloc(sizeof(int64_t) * (size_t)(ns + 1));
    int64_t *number = cs_malloc(sizeof(int64_t) * (size_t)(nc + 1));
    cs_linkage_segment_info *info = cs_malloc(sizeof *info * (size_t)(ns + 1));
    cs_atomic_file *af = seg_angular && number && info ? cs_atomic_open(path, err) : NULL;
    if (!af) {
        cs_free(seg_angular), cs_free(number), cs_free(info);
        return seg_angular && number && info ? err->status : cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    for (int64_t c = 0, n[2] = {0, 0}; c < nc; ++c) number[c] = ++n[rod_family(d, c)]; /* A1.., B1.. as cut files */
    for (int64_t s = 0; s < ns; ++s) seg_angular[s] = -1, cs_linkage_segment(lk, s, &info[s]);
    for (int64_t j = d->el0; j < d->el0 + f->nel[i]; ++j)
        if (f->el[j].kind == CS_KIT_ANGULAR) seg_angular[f->el[j].segment] = j;
    const bool *mirrored = cs_kit_projection_mirrored(f->pr);
    const int64_t *assign = cs_kit_projection_assignment(f->pr);
    cs_atomic_printf(af, err, "design,rod,beam,element,part,kind,mirrored,turned,joint,piece,corner_before,"
                              "angular_before,angle_before_deg,corner_after,angular_after,angle_after_deg\n");
    int64_t rod = -1, along = 0;
    for (int64_t j = d->el0; j < d->el0 + f->nel[i]; ++j) {
        const cs_kit_element *e = &f->el[j];
        if (e->kind == CS_KIT_ANGULAR) continue;
        along = e->rod == rod ? along + 1 : 1, rod = e->rod;
        int64_t before = -1, after = -1; /* the rod's segments into and out of the joint */
        for (int64_t s = 0; s < ns; ++s) {
            if (info[s].rod != e->rod) continue;
            if (info[s].joint_end == e->joint) before = s;
            if (info[s].joint_start == e->joint) after = s;
        }
        /* the piece laid end for end along the rod: a mirrored linear part, an end part at the rod's end */
        bool turned = e->kind == CS_KIT_LINEAR ? mirrored[j] : before >= 0;
        char part[24], piece[24] = "";
        cs_cut_part_name(e->kind, assign[j], part, sizeof part);
        if (f->piece_of[j] >= 0) snprintf(piece, sizeof piece, "%s", f->layout.beams[f->piece_of[j]].label);
        bool beam = e->rod >= 0 && e->rod < nc;
        cs_atomic_printf(af, err, "%d,%" PRId64 ",%s%" PRId64 ",%" PRId64 ",%s,%s,%d,%d,%" PRId64 ",%s", i + 1, e->rod,
                         beam ? (rod_family(d, e->rod) ? "B" : "A") : "?", beam ? number[e->rod] : 0, along, part,
                         kind_names[e->kind], mirrored[j] ? 1 : 0, turned ? 1 : 0, e->joint, piece);
        corner_fields(f, af, err, seg_angular, before);
        corner_fields(f, af, err, seg_angular, after);
        cs_atomic_printf(af, err, "\n");
    }
    cs_free(seg_angular), cs_free(number), cs_free(info);
    return cs_atomic_commit(&af, err);
}

cs_status cs_cli_kit_fab_write(const cs_cli_kit_fab *f, cs_atomic_dir *out, int first, cs_error *err)
{
    cs_status st = CS_OK;
    int n = 0;
    for (int64_t s = 0; s < f->layout.nsheets && st == CS_OK; ++s) {
        st = cs_cut_write_svg_sheet(&f->layout, s, NULL, cs_atomic_dir_file(out, first + n++), err);
        if (st == CS_OK) st = cs_cut_write_dxf_sheet(&f->layout, s, NULL, cs_atomic_dir_file(out, first + n++), err);
    }
    if (st == CS_OK) st = write_parts(f, cs_atomic_dir_file(out, first + n++), err);
    for (int i = 0; i < f->nd && st == CS_OK; ++i) st = write_assembly(f, i, cs_atomic_dir_file(out, first + n++), err);
    return st;
}

/* " (sheet 1: 1.5 mm thick, sheets 2-3: 3 mm thick)": the sheets of each stated thickness (its
 * sheets follow each other, thinnest first: cshell/fab.h design note), into buf; "" without any. */
static void sheet_thicknesses(const cs_cut_layout *l, char *buf, size_t size)
{
    size_t len = 0;
    buf[0] = 0;
    for (int64_t s0 = 0, s1 = 1; s0 < l->nsheets; s0 = s1++) {
        double t = l->sheet_thickness[s0];
        while (s1 < l->nsheets && l->sheet_thickness[s1] == t) ++s1;
        if (!(t > 0) || len >= size) continue;
        char range[64];
        if (s1 - s0 > 1) snprintf(range, sizeof range, "sheets %" PRId64 "-%" PRId64, s0 + 1, s1);
        else snprintf(range, sizeof range, "sheet %" PRId64, s0 + 1);
        len += (size_t)snprintf(buf + len, size - len, "%s%s: %.6g mm thick", len ? ", " : " (", range, t);
    }
    if (len && len < size) snprintf(buf + len, size - len, ")");
}

void cs_cli_kit_fab_summary(const cs_cli_kit_fab *f, const char *dir)
{
    int64_t n[2] = {0, 0}, corners = 0;
    for (int64_t b = 0; b < f->npieces; ++b) ++n[f->pieces[b].kind == CS_KIT_END ? 1 : 0];
    const cs_cut_layout *l = &f->layout;
    double area = 0;
    for (int64_t s = 0; s < l->nsheets; ++s) area += l->sheet_area[s];
    int64_t np = cs_kit_projection_nparts(f->pr, CS_KIT_ANGULAR);
    for (int64_t p = 0; p < np; ++p) corners += connectors(f, p);
    char thick[64 * (CS_CLI_KIT_MAX_DESIGNS + 1)]; /* a thickness per design at most */
    sheet_thicknesses(l, thick, sizeof thick);
    fprintf(stderr, "kit: pieces to cut: %" PRId64 " (%" PRId64 " linear, %" PRId64 " end; %s) on %" PRId64
            " sheet%s of %.1f x %.1f mm%s, %.1f %% material use; %" PRId64 " corner connectors of %" PRId64
            " angular parts -> %s/parts_sheet_1.svg, parts.csv, assembly_design1.csv\n",
            f->npieces, n[0], n[1], f->a.copies == CS_CUT_COPIES_ALL ? "one per use" : "reused from design to design",
            l->nsheets, l->nsheets > 1 ? "s" : "", l->width, l->height, thick,
            l->nsheets ? 100 * area / ((double)l->nsheets * l->width * l->height) : 0.0, corners, np, dir);
}
