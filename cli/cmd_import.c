/* `cshell import`: a C-shell design (cshell.design/1) from a planar curve network drawn in CAD,
 * DXF or SVG (docs/cli.md). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/drawing.h"
#include "commands.h"

static const char cs_import_help[] =
    "usage: cshell import DRAWING.dxf|DRAWING.svg -o DESIGN.json [options]\n\n"
    "Read a planar curve network drawn in CAD (DXF: LINE, LWPOLYLINE, POLYLINE, ARC; SVG: path\n"
    "with M/L/H/V/C/Z, polyline, polygon; millimetres, SVG y down) and write the C-shell design it\n"
    "describes: curves whose ends meet going on straight are joined, every crossing of two curves\n"
    "(or an end on another curve) is a joint, other ends are free ends, the curves are split into\n"
    "two families by colouring; each segment's control points follow the drawn shape.\n\n"
    "options:\n"
    "  -o, --output FILE      the design (cshell.design/1)\n"
    "      --tolerance MM     how close curves must come to meet, default 0.01\n"
    "      --control-points K control points per segment, default 2\n"
    "      --width MM         in-plane beam width, default 8\n"
    "      --thickness MM     beam thickness, default 2\n"
    "  -h, --help             show this help\n\n"
    "exit codes: 0 success, 2 usage error, 3 a drawing that is not a C-shell network (the message\n"
    "names the curve: no crossing, closed, three curves at a point, not two families) or malformed,\n"
    "4 file not readable or writable, 6 internal error.\n";

enum { CS_IOPT_OUTPUT, CS_IOPT_TOL, CS_IOPT_K, CS_IOPT_WIDTH, CS_IOPT_THICK, CS_IOPT_HELP };

static const cs_cli_option cs_import_options[] = {
    [CS_IOPT_OUTPUT] = {"output", 'o', true},   [CS_IOPT_TOL] = {"tolerance", 0, true},
    [CS_IOPT_K] = {"control-points", 0, true},  [CS_IOPT_WIDTH] = {"width", 0, true},
    [CS_IOPT_THICK] = {"thickness", 0, true},   [CS_IOPT_HELP] = {"help", 'h', false},
    {NULL, 0, false},
};

int cs_cmd_import(int argc, char **argv)
{
    const char *input = NULL, *output = NULL, *value = NULL;
    double tol = 0.01, k = 2, width = 8, thick = 2;
    cs_cli_args it;
    cs_cli_args_init(&it, "import", argc, argv);
    int opt;
    while ((opt = cs_cli_next(&it, cs_import_options, &value)) != CS_CLI_END) {
        bool ok = true;
        switch (opt) {
        case CS_CLI_BAD: return CS_EXIT_USAGE;
        case CS_IOPT_HELP: fputs(cs_import_help, stdout); return CS_EXIT_OK;
        case CS_CLI_POSITIONAL:
            if (input) return cs_cli_usage_error("import", "unexpected argument '%s'", value);
            input = value;
            break;
        case CS_IOPT_OUTPUT: output = value; break;
        case CS_IOPT_TOL: ok = cs_cli_positive("import", "tolerance", value, &tol); break;
        case CS_IOPT_K:
            ok = cs_cli_number("import", "control-points", value, 1, 8, false, &k);
            if (ok && k != floor(k)) ok = false, cs_cli_usage_error("import", "option '--control-points': %s is not an integer", value);
            break;
        case CS_IOPT_WIDTH: ok = cs_cli_positive("import", "width", value, &width); break;
        case CS_IOPT_THICK: ok = cs_cli_positive("import", "thickness", value, &thick); break;
        }
        if (!ok) return CS_EXIT_USAGE;
    }
    if (!input) return cs_cli_usage_error("import", "missing the drawing (.dxf or .svg)");
    if (!output) return cs_cli_usage_error("import", "missing the design file (-o DESIGN.json)");
    if (!cs_cli_ends_with(input, ".dxf") && !cs_cli_ends_with(input, ".svg"))
        return cs_cli_usage_error("import", "cannot tell the drawing's format of '%s': use a .dxf or .svg name", input);
    const cs_cli_file files[] = {{input, "drawing", false}, {output, "-o", true}};
    if (!cs_cli_distinct("import", 2, files)) return CS_EXIT_USAGE;
    cs_error err;
    cs_error_clear(&err);
    cs_drawing d;
    cs_status st = cs_drawing_load(input, &d, &err);
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(st);
    }
    cs_drawing_design g;
    st = cs_drawing_to_design(&d, 1e-3 * tol, (int64_t)k, &g, &err);
    int64_t ndrawn = d.ncurves;
    cs_drawing_free(&d);
    if (st != CS_OK) {
        cs_cli_error("%s: %s", input, err.message);
        return cs_cli_exit_code(st);
    }
    cs_design_write_def w = cs_design_write_def_default();
    w.name = "imported", w.width = 1e-3 * width, w.height = 1e-3 * thick, w.control_points = (int64_t)k;
    w.nnodes = g.nnodes, w.xy = g.xy, w.ncurves = g.ncurves, w.curves = g.curves, w.offsets = g.offsets;
    st = cs_design_file_write(&w, output, &err);
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
    } else {
        int64_t fam[2] = {0, 0};
        for (int64_t c = 0; c < g.ncurves; ++c) ++fam[g.family[c]];
        fprintf(stderr, "import: %" PRId64 " drawn curves -> %" PRId64 " curves (%" PRId64 " and %" PRId64 " in the two "
                "families), %" PRId64 " joints, %" PRId64 " free ends -> %s\n", ndrawn, g.ncurves, fam[0], fam[1],
                g.njoints, g.nnodes - g.njoints, output);
    }
    cs_drawing_design_free(&g);
    return st == CS_OK ? CS_EXIT_OK : cs_cli_exit_code(st);
}
