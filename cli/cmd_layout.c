/* `cshell layout`: the flat beams of a cshell.design/1 file as laser-cutting files (SVG or DXF
 * R12 in millimetres) and an optional beam list (docs/cli.md). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cshell/design_format.h"
#include "cshell/fab.h"
#include "commands.h"

static const char cs_layout_help[] =
    "usage: cshell layout DESIGN.json -o CUT.svg|CUT.dxf [options]\n\n"
    "Lay out the flat beams of a design (cshell.design/1) for laser cutting: one closed outline\n"
    "per curve (its centreline offset by half the section width, the in-plane extent along u),\n"
    "widened around the joints, a hole at every joint on every beam, an engraved label; the\n"
    "beams are turned end to end horizontal and packed in rows, family A then family B.\n"
    "Millimetres, one layer per family (SVG groups family_A, family_B, engrave; DXF layers\n"
    "FAMILY_A, FAMILY_B, ENGRAVE), hairline strokes, no fill.\n\n"
    "options:\n"
    "  -o, --output FILE       cut file, .svg or .dxf (R12, $INSUNITS 4)\n"
    "      --hole-diameter MM  joint hole diameter, default 3 (0: no holes)\n"
    "      --widen MM          extra beam width around each joint, default 0 (at most 10 widths)\n"
    "      --square-ends       square beam ends (default round)\n"
    "      --sheet-width MM    row length of the packing, default 600\n"
    "      --gap MM            spacing between beams, default 5\n"
    "      --csv FILE          beam list: beam,label,family,length_mm,holes,bounding box (mm)\n"
    "  -h, --help              show this help\n\n"
    "Output files are written atomically. A beam whose outline crosses itself (a curvature\n"
    "radius below its half width) gets a warning line; the files are still written.\n\n"
    "exit codes: 0 success, 2 usage error (also an output that is neither .svg nor .dxf, a\n"
    "hole wider than the widened beam, a widening over 10 beam widths, a gap wider than the\n"
    "sheet), 3 invalid design, 4 file not readable or writable, 6 internal error.\n";

enum { CS_LOPT_OUTPUT, CS_LOPT_HOLE, CS_LOPT_WIDEN, CS_LOPT_SQUARE, CS_LOPT_SHEET, CS_LOPT_GAP, CS_LOPT_CSV,
       CS_LOPT_HELP };

static const cs_cli_option cs_layout_options[] = {
    [CS_LOPT_OUTPUT] = {"output", 'o', true},       [CS_LOPT_HOLE] = {"hole-diameter", 0, true},
    [CS_LOPT_WIDEN] = {"widen", 0, true},           [CS_LOPT_SQUARE] = {"square-ends", 0, false},
    [CS_LOPT_SHEET] = {"sheet-width", 0, true},     [CS_LOPT_GAP] = {"gap", 0, true},
    [CS_LOPT_CSV] = {"csv", 0, true},               [CS_LOPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

int cs_cmd_layout(int argc, char **argv)
{
    const char *input = NULL, *output = NULL, *csv = NULL, *value = NULL;
    cs_cut_def def = cs_cut_def_default();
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
        case CS_LOPT_HOLE: ok = cs_cli_number("layout", "hole-diameter", value, 0, INFINITY, false, &def.hole_diameter); break;
        case CS_LOPT_WIDEN: ok = cs_cli_number("layout", "widen", value, 0, INFINITY, false, &def.widen); break;
        case CS_LOPT_SQUARE: def.square_ends = true; break;
        case CS_LOPT_SHEET: ok = cs_cli_positive("layout", "sheet-width", value, &def.sheet_width); break;
        case CS_LOPT_GAP: ok = cs_cli_number("layout", "gap", value, 0, INFINITY, false, &def.gap); break;
        }
        if (!ok) return CS_EXIT_USAGE;
    }
    if (!input) return cs_cli_usage_error("layout", "missing the design file");
    if (!output) return cs_cli_usage_error("layout", "missing the cut file (-o CUT.svg or -o CUT.dxf)");
    bool svg = cs_cli_ends_with(output, ".svg"), dxf = cs_cli_ends_with(output, ".dxf");
    if (!svg && !dxf)
        return cs_cli_usage_error("layout", "cannot tell the cut file format of '%s': use a .svg or .dxf name", output);
    const cs_cli_file files[] = {{input, "design", false}, {output, "-o", true}, {csv, "--csv", true}};
    if (!cs_cli_distinct("layout", 3, files)) return CS_EXIT_USAGE;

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
    st = svg ? cs_cut_write_svg(&l, output, &err) : cs_cut_write_dxf(&l, output, &err);
    if (st == CS_OK && csv) st = cs_cut_write_csv(&l, csv, &err);
    int code = CS_EXIT_OK;
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(st);
    } else {
        int64_t fam[2] = {0, 0}, holes = 0;
        for (int64_t b = 0; b < l.nbeams; ++b) {
            const cs_cut_beam *bm = &l.beams[b];
            ++fam[bm->family], holes += bm->nholes;
            if (bm->self_intersecting)
                cs_cli_error("warning: %s: beam %s: the outline crosses itself (smallest curvature radius %.3g mm, "
                             "half width up to %.3g mm)", input, bm->label, bm->min_radius, bm->max_half_width);
        }
        fprintf(stderr, "layout: %" PRId64 " beams (%" PRId64 " in family A, %" PRId64 " in B), %" PRId64
                " holes, sheet %.1f x %.1f mm -> %s\n", l.nbeams, fam[0], fam[1], holes, l.width, l.height, output);
    }
    cs_cut_free(&l);
    cs_design_file_destroy(&f);
    return code;
}
