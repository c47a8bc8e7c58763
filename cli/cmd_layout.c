/* `cshell layout`: the flat beams of a cshell.design/1 file as laser-cutting files (SVG or DXF
 * R12 in millimetres, one per sheet), an optional beam list, an assembly sheet and an assembly
 * list (docs/cli.md). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cshell/deploy.h"
#include "cshell/design_format.h"
#include "cshell/fab.h"
#include "cshell/linkage_format.h"
#include "analyze_report.h"
#include "commands.h"

static const char cs_layout_help[] =
    "usage: cshell layout DESIGN.json -o CUT.svg|CUT.dxf [options]\n\n"
    "Lay out the flat beams of a design (cshell.design/1) for laser cutting: one closed outline\n"
    "per curve (its centreline offset by half the section width, the in-plane extent along u),\n"
    "widened around the joints, a hole at every joint on every beam with the joint's ID (its\n"
    "linkage joint index) engraved beside it, the beam's name (A1.., B1..) engraved; the beams are\n"
    "nested on sheets of the bed size: true shapes, curved beams into each other's bends (or their\n"
    "smallest fitting rectangles packed by MaxRects with --packing boxes). A closed curve (a ring)\n"
    "is one beam of two closed outlines, outer and inner, without ends; other beams nest in its\n"
    "hole (with --packing shapes).\n"
    "Millimetres, x right, y up from each sheet's lower left corner in every file; layers cut\n"
    "(outlines, holes), engrave (labels as outlines: glyph paths in SVG, a single-stroke font in\n"
    "DXF) and score (centrelines with --score). One sheet: the -o file; more: NAME-1.svg,\n"
    "NAME-2.svg, ... beside it.\n\n"
    "options:\n"
    "  -o, --output FILE       cut file, .svg or .dxf (R12, $INSUNITS 4)\n"
    "      --sheet WxH         bed size in mm (e.g. 600x400): as many sheets as needed\n"
    "      --sheet-width MM    bed width with an unbounded height (one sheet), default 600\n"
    "      --gap MM            spacing between beams and margin along the sheet edges, default 5\n"
    "      --packing KIND      shapes (nest the outlines, default) or boxes (their rectangles)\n"
    "      --hole-diameter MM  joint hole diameter, default 3 (0: no holes)\n"
    "      --widen MM          extra beam width around each joint, default 0 (at most 10 widths)\n"
    "      --square-ends       square beam ends (default round; rings have none)\n"
    "      --no-joint-labels   do not engrave the joint IDs beside the holes\n"
    "      --colors LIST       layer colours, e.g. cut=#ff0000,engrave=#0000ff,score=#00a000\n"
    "                          (the defaults)\n"
    "      --hairline MM       stroke width of cut and score lines, default 0.025\n"
    "      --preview-width MM  stroke width a browser shows (SVG @media screen), default 0.3; 0: none\n"
    "      --score             score (engrave as lines) every beam's centreline\n"
    "      --csv FILE          beam list: beam,label,family,sheet,length_mm,holes,bounding box (mm)\n"
    "      --assembly FILE     assembly sheet (.svg, .pdf or .png): the flat layout with beam names,\n"
    "                          joint IDs and arrows showing which way the joints turn when deploying\n"
    "      --assembly-list FILE  per beam, its holes in order: beam,label,family,hole,joint,s_mm,x_mm,y_mm\n"
    "      --no-deploy         do not deploy the design for the utilization line\n"
    "  -h, --help              show this help\n\n"
    "Output files are written atomically. A beam whose outline crosses itself gets a warning line\n"
    "naming the cause (a curvature radius below its half width, or two stretches of the beam, such\n"
    "as its two ends, closer than its width); the files are still written. The summary gives each\n"
    "sheet's material use (the beams' outline area over the sheet's area). The flat beams are\n"
    "stress-free; with a deployment in the design and a yield stress in its materials, the design\n"
    "is deployed (as cshell deploy would) and its utilization (largest von Mises stress over the\n"
    "yield stress) reported, with a warning for every rod above 1.\n\n"
    "exit codes: 0 success, 2 usage error (also an output that is neither .svg nor .dxf, a\n"
    "hole wider than the widened beam, a widening over 10 beam widths, a gap wider than the\n"
    "sheet), 3 invalid design (also a beam that fits the sheet in no orientation), 4 file not\n"
    "readable or writable, 6 internal error.\n";

enum { CS_LOPT_OUTPUT, CS_LOPT_HOLE, CS_LOPT_WIDEN, CS_LOPT_SQUARE, CS_LOPT_SHEET_W, CS_LOPT_SHEET, CS_LOPT_GAP,
       CS_LOPT_CSV, CS_LOPT_NOJL, CS_LOPT_COLORS, CS_LOPT_HAIR, CS_LOPT_PREVIEW, CS_LOPT_SCORE, CS_LOPT_ASM,
       CS_LOPT_ASMLIST, CS_LOPT_PACKING, CS_LOPT_NODEPLOY, CS_LOPT_HELP };

static const cs_cli_option cs_layout_options[] = {
    [CS_LOPT_OUTPUT] = {"output", 'o', true},       [CS_LOPT_HOLE] = {"hole-diameter", 0, true},
    [CS_LOPT_WIDEN] = {"widen", 0, true},           [CS_LOPT_SQUARE] = {"square-ends", 0, false},
    [CS_LOPT_SHEET_W] = {"sheet-width", 0, true},   [CS_LOPT_SHEET] = {"sheet", 0, true},
    [CS_LOPT_GAP] = {"gap", 0, true},               [CS_LOPT_CSV] = {"csv", 0, true},
    [CS_LOPT_NOJL] = {"no-joint-labels", 0, false}, [CS_LOPT_COLORS] = {"colors", 0, true},
    [CS_LOPT_HAIR] = {"hairline", 0, true},         [CS_LOPT_PREVIEW] = {"preview-width", 0, true},
    [CS_LOPT_SCORE] = {"score", 0, false},          [CS_LOPT_ASM] = {"assembly", 0, true},
    [CS_LOPT_ASMLIST] = {"assembly-list", 0, true}, [CS_LOPT_PACKING] = {"packing", 0, true},
    [CS_LOPT_NODEPLOY] = {"no-deploy", 0, false},   [CS_LOPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

bool cs_cli_sheet(const char *cmd, const char *arg, cs_cut_def *def)
{
    char *end = NULL;
    double w = strtod(arg, &end), h = 0;
    bool ok = end != arg && (*end == 'x' || *end == 'X');
    if (ok) {
        const char *p = end + 1;
        h = strtod(p, &end);
        ok = end != p && *end == 0 && isfinite(w) && isfinite(h) && w > 0 && h > 0;
    }
    if (!ok) {
        cs_cli_usage_error(cmd, "option '--sheet': '%s' is not WIDTHxHEIGHT in mm (e.g. 600x400)", arg);
        return false;
    }
    def->sheet_width = w, def->sheet_height = h;
    return true;
}

/* The name of sheet k's file: the -o name for a single sheet, else NAME-k.EXT. */
static void layout_sheet_path(char *buf, size_t n, const char *output, int64_t k, int64_t nsheets)
{
    if (nsheets <= 1) {
        snprintf(buf, n, "%s", output);
        return;
    }
    size_t len = strlen(output) - 4; /* ".svg" or ".dxf" */
    snprintf(buf, n, "%.*s-%" PRId64 "%s", (int)len, output, k + 1, output + len);
}

/* The target mean opening angle of the design's deployment (rad; NAN when it has none). */
static double layout_target(const cs_design_file *f, const cs_cut_layout *l)
{
    cs_error err;
    cs_error_clear(&err);
    cs_linkage_file *lf = cs_design_file_linkage(f, &err);
    if (!lf) return NAN;
    cs_linkage_deployment dep = cs_linkage_file_deployment(lf);
    cs_linkage_file_destroy(&lf);
    if (!isnan(dep.angle)) return dep.angle;
    if (!isnan(dep.delta)) return cs_cut_mean_opening_angle(l) + dep.delta;
    return NAN;
}

/* The utilization (von Mises over the yield stress) the beams will see: the design deployed as its
 * deployment says, with cshell deploy's defaults (eigen branching, the file's bump); one line, and a
 * warning per rod above 1. The flat layout itself is stress-free (a design's rest state). */
static void layout_utilization(const char *input, const cs_design_file *f)
{
    cs_error err;
    cs_error_clear(&err);
    cs_linkage_file *lf = cs_design_file_linkage(f, &err);
    cs_linkage *lk = lf ? cs_linkage_file_create(lf, &err) : NULL;
    cs_linkage_deployment dep = lf ? cs_linkage_file_deployment(lf) : (cs_linkage_deployment){NAN, NAN, 0, 0};
    double *vm = lk ? cs_malloc(sizeof(double) * (size_t)cs_linkage_von_mises_count(lk)) : NULL;
    double *q = lk ? cs_malloc(sizeof(double) * (size_t)cs_linkage_nvars(lk)) : NULL;
    const double *yield = lf ? cs_linkage_file_yield_stress(lf) : NULL;
    bool any_yield = false;
    for (int64_t s = 0; lk && s < cs_linkage_nsegments(lk); ++s) any_yield |= yield[s] > 0;
    if (!vm || !q) {
        cs_cli_error("warning: %s: utilization not evaluated: %s", input, lk ? "out of memory" : err.message);
    } else if (isnan(dep.angle) && isnan(dep.delta)) {
        fprintf(stderr, "layout: %s: the flat layout is stress-free; the design has no deployment: utilization of "
                "the deployed state not evaluated\n", input);
    } else if (!any_yield) {
        fprintf(stderr, "layout: %s: the flat layout is stress-free; no material gives a yield stress: "
                "utilization of the deployed state not evaluated\n", input);
    } else {
        double start = cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)];
        cs_deploy_def def = cs_deploy_def_default();
        def.target_angle = isnan(dep.angle) ? start + dep.delta : dep.angle;
        def.steps = dep.steps, def.perturbation = cs_linkage_file_perturbation(lf, 0);
        def.materials = cs_linkage_file_stress(lf);
        memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)cs_linkage_nvars(lk));
        cs_status st = cs_linkage_deploy(lk, q, &def, NULL, &err);
        if (st == CS_OK) st = cs_linkage_von_mises(lk, cs_linkage_state(lk), def.materials, vm, NULL, &err);
        if (st != CS_OK) {
            cs_cli_error("warning: %s: the deployment to %.4g deg failed (%s): utilization not evaluated", input,
                         def.target_angle / CS_DEG, err.message);
        } else {
            double vmax = 0;
            for (int64_t i = 0; i < cs_linkage_von_mises_count(lk); ++i) vmax = fmax(vmax, vm[i]);
            double u = cs_linkage_utilization(lk, vm, yield, NULL, NULL);
            fprintf(stderr, "layout: %s: the flat layout is stress-free; deployed to %.4g deg (as cshell deploy "
                    "would): max von Mises %.4g MPa, utilization %.4g\n", input, def.target_angle / CS_DEG, vmax * 1e-6,
                    u);
            cs_cli_utilization_warnings("layout", input, lk, lf, vm);
        }
    }
    cs_free(vm), cs_free(q);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&lf);
}

static void layout_warn(const char *input, const cs_cut_beam *bm)
{
    if (!bm->self_intersecting) return;
    double h = bm->max_half_width;
    if (bm->near_distance < 2 * h) {
        bool ends = bm->near_s[0] < 2 * h && bm->near_s[1] > bm->length - 2 * h;
        if (ends)
            cs_cli_error("warning: %s: beam %s: the outline crosses itself: the beam's two ends overlap (%.3g mm "
                         "apart, closer than the %.3g mm width; leave a gap of at least the width between them)", input,
                         bm->label, bm->near_distance, 2 * h);
        else
            cs_cli_error("warning: %s: beam %s: the outline crosses itself: the beam comes within %.3g mm of itself "
                         "(at %.1f and %.1f mm along it, closer than its %.3g mm width)", input, bm->label,
                         bm->near_distance, bm->near_s[0], bm->near_s[1], 2 * h);
    } else {
        cs_cli_error("warning: %s: beam %s: the outline crosses itself (smallest curvature radius %.3g mm, "
                     "half width up to %.3g mm)", input, bm->label, bm->min_radius, h);
    }
}

int cs_cmd_layout(int argc, char **argv)
{
    const char *input = NULL, *output = NULL, *csv = NULL, *value = NULL, *assembly = NULL, *asmlist = NULL;
    cs_cut_def def = cs_cut_def_default();
    cs_cut_style style = cs_cut_style_default();
    bool deployed = true;
    cs_cli_args it;
    cs_cli_args_init(&it, "layout", argc, argv);
    int k;
    while ((k = cs_cli_next(&it, cs_layout_options, &value)) != CS_CLI_END) {
        bool ok = true;
        switch (k) {
        case CS_CLI_BAD: return CS_EXIT_USAGE;
        case CS_LOPT_HELP: fputs(cs_layout_help, stdout); return CS_EXIT_OK;
        case CS_CLI_POSITIONAL:
            if (input) return cs_cli_usage_error("layout", "unexpected argument '%s'", value);
            input = value;
            break;
        case CS_LOPT_OUTPUT: output = value; break;
        case CS_LOPT_CSV: csv = value; break;
        case CS_LOPT_ASM: assembly = value; break;
        case CS_LOPT_ASMLIST: asmlist = value; break;
        case CS_LOPT_HOLE: ok = cs_cli_number("layout", "hole-diameter", value, 0, INFINITY, false, &def.hole_diameter); break;
        case CS_LOPT_WIDEN: ok = cs_cli_number("layout", "widen", value, 0, INFINITY, false, &def.widen); break;
        case CS_LOPT_SQUARE: def.square_ends = true; break;
        case CS_LOPT_NODEPLOY: deployed = false; break;
        case CS_LOPT_NOJL: def.joint_labels = false; break;
        case CS_LOPT_SCORE: style.score_centerlines = true; break;
        case CS_LOPT_SHEET_W:
            ok = cs_cli_positive("layout", "sheet-width", value, &def.sheet_width);
            def.sheet_height = 0;
            break;
        case CS_LOPT_SHEET: ok = cs_cli_sheet("layout", value, &def); break;
        case CS_LOPT_PACKING:
            if (!strcmp(value, "shapes")) def.packing = CS_CUT_PACK_SHAPES;
            else if (!strcmp(value, "boxes")) def.packing = CS_CUT_PACK_BOXES;
            else return cs_cli_usage_error("layout", "option '--packing': '%s' is neither shapes nor boxes", value);
            break;
        case CS_LOPT_GAP: ok = cs_cli_number("layout", "gap", value, 0, INFINITY, false, &def.gap); break;
        case CS_LOPT_HAIR: ok = cs_cli_positive("layout", "hairline", value, &style.hairline); break;
        case CS_LOPT_PREVIEW:
            ok = cs_cli_number("layout", "preview-width", value, 0, INFINITY, false, &style.preview_width);
            break;
        case CS_LOPT_COLORS: {
            cs_error e;
            cs_error_clear(&e);
            if (cs_cut_style_parse_colors(&style, value, &e) != CS_OK)
                return cs_cli_usage_error("layout", "option '--colors': %s", e.message);
            break;
        }
        }
        if (!ok) return CS_EXIT_USAGE;
    }
    if (!input) return cs_cli_usage_error("layout", "missing the design file");
    if (!output) return cs_cli_usage_error("layout", "missing the cut file (-o CUT.svg or -o CUT.dxf)");
    bool svg = cs_cli_ends_with(output, ".svg"), dxf = cs_cli_ends_with(output, ".dxf");
    if (!svg && !dxf)
        return cs_cli_usage_error("layout", "cannot tell the cut file format of '%s': use a .svg or .dxf name", output);
    if (assembly && !cs_cli_ends_with(assembly, ".svg") && !cs_cli_ends_with(assembly, ".pdf") &&
        !cs_cli_ends_with(assembly, ".png"))
        return cs_cli_usage_error("layout", "option '--assembly': use a .svg, .pdf or .png name, not '%s'", assembly);
    const cs_cli_file files[] = {{input, "design", false},  {output, "-o", true},          {csv, "--csv", true},
                                 {assembly, "--assembly", true}, {asmlist, "--assembly-list", true}};
    if (!cs_cli_distinct("layout", 5, files)) return CS_EXIT_USAGE;

    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_load(input, &err);
    if (!f) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    cs_cut_source src = {cs_design_file_def(f), cs_design_file_q(f), cs_design_file_families(f),
                         cs_design_file_beam_width(f)};
    const char *field = NULL;
    if (cs_cut_def_check(&def, src.beam_width, &field, &err) != CS_OK) { /* bounds relative to the beam */
        char option[32];
        snprintf(option, sizeof option, "%s", field ? field : "?");
        for (char *c = option; *c; ++c)
            if (*c == '_') *c = '-';
        if (!strcmp(option, "sheet-height")) snprintf(option, sizeof option, "sheet");
        cs_design_file_destroy(&f);
        return cs_cli_usage_error("layout", "option '--%s': %s", option, err.message);
    }
    cs_cut_layout l;
    cs_status st = cs_cut_build(&src, &def, &l, &err);
    if (st != CS_OK) {
        cs_cli_error("%s: %s", input, err.message);
        cs_design_file_destroy(&f);
        return cs_cli_exit_code(st);
    }
    size_t plen = strlen(output) + 32;
    char *path = cs_malloc(plen);
    if (!path) st = cs_error_set(&err, CS_ERR_NOMEM, "out of memory");
    for (int64_t s = 0; s < l.nsheets && st == CS_OK; ++s) {
        layout_sheet_path(path, plen, output, s, l.nsheets);
        st = svg ? cs_cut_write_svg_sheet(&l, s, &style, path, &err) : cs_cut_write_dxf_sheet(&l, s, &style, path, &err);
    }
    if (st == CS_OK && csv) st = cs_cut_write_csv(&l, csv, &err);
    if (st == CS_OK && asmlist) st = cs_cut_write_assembly_list(&l, asmlist, &err);
    if (st == CS_OK && assembly) st = cs_cut_write_assembly(&l, layout_target(f, &l), assembly, &err);
    int code = CS_EXIT_OK;
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(st);
    } else {
        int64_t fam[2] = {0, 0}, holes = 0;
        for (int64_t b = 0; b < l.nbeams; ++b) {
            ++fam[l.beams[b].family], holes += l.beams[b].nholes;
            layout_warn(input, &l.beams[b]);
        }
        fprintf(stderr, "layout: %" PRId64 " beams (%" PRId64 " in family A, %" PRId64 " in B), %" PRId64
                " holes, %" PRId64 " sheet%s of %.1f x %.1f mm -> %s\n", l.nbeams, fam[0], fam[1], holes, l.nsheets,
                l.nsheets == 1 ? "" : "s", l.width, l.height, output);
        for (int64_t s = 0; s < l.nsheets; ++s) {
            int64_t n = 0;
            for (int64_t b = 0; b < l.nbeams; ++b) n += l.beams[b].sheet == s;
            layout_sheet_path(path, plen, output, s, l.nsheets);
            fprintf(stderr, "layout: sheet %" PRId64 ": %" PRId64 " beams, material use %.1f %% -> %s\n", s + 1, n,
                    100 * l.sheet_area[s] / (l.width * l.height), path);
        }
        if (deployed) layout_utilization(input, f);
    }
    cs_free(path);
    cs_cut_free(&l);
    cs_design_file_destroy(&f);
    return code;
}
