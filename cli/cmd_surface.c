/* `cshell surface`: a target surface (cshell.surface/1) from a named shape and a few parameters,
 * or an existing surface file, with an optional uv-sampled OBJ mesh for viewing and for
 * `cshell optimize --target` (docs/cli.md). The shapes belong to the library
 * (include/cshell/surface_shape.h); this file reads the command line, prints a summary and writes
 * the files. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"

static const char cs_surface_help[] =
    "usage: cshell surface KIND [options] -o SURFACE.json [--obj MESH.obj]\n"
    "       cshell surface SURFACE.json [-o COPY.json] [--obj MESH.obj]\n\n"
    "Make a target surface for inverse design (`cshell flatten`): a B-spline patch S(u, v) on\n"
    "[0, 1]^2 (cshell.surface/1), standing on a square plan centred on the origin, z up; or read\n"
    "a surface file and export it. Lengths in metres.\n\n"
    "kinds:\n"
    "  dome     spherical cap through the plan corners, apex --height above them (at most the\n"
    "           half diagonal), least-squares bicubic fit\n"
    "  saddle   hyperbolic paraboloid z = height ((2u-1)^2 - (2v-1)^2), exact biquadratic\n"
    "  vault    barrel vault: circular arc of span --size and rise --height (at most size/2)\n"
    "           along u, straight along v for --length, exact rational\n"
    "  bumps    flat square with --bumps x --bumps Gaussian bumps of --height, least-squares fit\n\n"
    "options:\n"
    "      --size M              plan side (vault: span), default 1\n"
    "      --height M            default 0.3\n"
    "      --length M            vault: length along its axis, default the size\n"
    "      --bumps N             bumps: bumps per side, 1..16, default 2\n"
    "      --bump-width F        bumps: standard deviation / cell size, in (0, 2], default 0.3\n"
    "      --control-points N    dome, bumps: control points per direction, 4..200, default 12\n"
    "      --samples N           dome, bumps: fitted samples per direction, default 64\n"
    "      --name TEXT           default the kind; --description TEXT default the command\n"
    "  -o, --output FILE         the surface file (required with a KIND)\n"
    "      --obj FILE            the patch sampled on a uv grid: an OBJ triangle mesh with vt\n"
    "      --obj-cells N         cells per direction of that mesh, 1..4096, default 32\n"
    "  -h, --help                show this help\n\n"
    "A summary line goes to stderr (control points, fit error, area, bounding box). Output files\n"
    "are written atomically.\n\n"
    "exit codes: 0 success, 2 usage error (unknown kind or option, a value out of range, an option\n"
    "that does not apply to the kind), 3 invalid surface file, 4 file not readable or writable,\n"
    "6 internal error.\n";

enum { S_OUTPUT, S_OBJ, S_CELLS, S_SIZE, S_HEIGHT, S_LENGTH, S_BUMPS, S_WIDTH, S_CP, S_SAMPLES, S_NAME, S_DESC,
       S_HELP, S_COUNT };

static const cs_cli_option cs_surface_options[] = {
    [S_OUTPUT] = {"output", 'o', true},   [S_OBJ] = {"obj", 0, true},
    [S_CELLS] = {"obj-cells", 0, true},   [S_SIZE] = {"size", 0, true},
    [S_HEIGHT] = {"height", 0, true},     [S_LENGTH] = {"length", 0, true},
    [S_BUMPS] = {"bumps", 0, true},       [S_WIDTH] = {"bump-width", 0, true},
    [S_CP] = {"control-points", 0, true}, [S_SAMPLES] = {"samples", 0, true},
    [S_NAME] = {"name", 0, true},         [S_DESC] = {"description", 0, true},
    [S_HELP] = {"help", 'h', false},      {NULL, 0, false},
};

/* Kinds an option applies to (bits of cs_surface_kind); 0: every kind and surface files. */
static unsigned option_kinds(int k)
{
    const unsigned all = 15, fitted = (1u << CS_SURFACE_DOME) | (1u << CS_SURFACE_BUMPS);
    switch (k) {
    case S_SIZE: case S_HEIGHT: case S_NAME: case S_DESC: return all;
    case S_LENGTH: return 1u << CS_SURFACE_VAULT;
    case S_BUMPS: case S_WIDTH: return 1u << CS_SURFACE_BUMPS;
    case S_CP: case S_SAMPLES: return fitted;
    }
    return 0;
}

typedef struct surface_args {
    const char *input, *output, *obj, *name, *description;
    bool from_file;
    cs_surface_shape_def shape;
    int cells;
} surface_args;

static bool read_option(surface_args *a, int k, const char *v)
{
    int n = 0;
    bool ok = true;
    switch (k) {
    case S_OUTPUT: a->output = v; break;
    case S_OBJ: a->obj = v; break;
    case S_NAME: a->name = v; break;
    case S_DESC: a->description = v; break;
    case S_CELLS: ok = cs_cli_int("surface", "obj-cells", v, 1, 4096, &a->cells); break;
    case S_SIZE: ok = cs_cli_positive("surface", "size", v, &a->shape.size); break;
    case S_HEIGHT: ok = cs_cli_positive("surface", "height", v, &a->shape.height); break;
    case S_LENGTH: ok = cs_cli_positive("surface", "length", v, &a->shape.length); break;
    case S_WIDTH: ok = cs_cli_positive("surface", "bump-width", v, &a->shape.bump_width); break;
    case S_BUMPS: ok = cs_cli_int("surface", "bumps", v, 1, 16, &n), a->shape.bumps = n; break;
    case S_CP: ok = cs_cli_int("surface", "control-points", v, 4, 200, &n), a->shape.control_points = n; break;
    case S_SAMPLES: ok = cs_cli_int("surface", "samples", v, 4, 2000, &n), a->shape.samples = n; break;
    }
    return ok;
}

/* Parse the command line: CS_EXIT_OK to go on, -1 after --help, else a usage exit code. */
static int parse(int argc, char **argv, surface_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "surface", argc, argv);
    const char *value = NULL;
    int k;
    while ((k = cs_cli_next(&it, cs_surface_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == S_HELP) {
            fputs(cs_surface_help, stdout);
            return -1;
        }
        if (k == CS_CLI_POSITIONAL) {
            if (a->input) return cs_cli_usage_error("surface", "unexpected argument '%s'", value);
            a->input = value;
        } else if (!read_option(a, k, value)) {
            return CS_EXIT_USAGE;
        }
    }
    if (!a->input) return cs_cli_usage_error("surface", "missing the kind (dome, saddle, vault, bumps) or a surface file");
    a->from_file = cs_cli_ends_with(a->input, ".json");
    cs_surface_kind kind = CS_SURFACE_DOME;
    if (!a->from_file && !cs_surface_kind_from_name(a->input, &kind))
        return cs_cli_usage_error("surface", "unknown kind '%s' (dome, saddle, vault, bumps, or a .json surface file)",
                                  a->input);
    a->shape.kind = kind;
    for (int o = 0; o < S_COUNT; ++o) {
        unsigned kinds = option_kinds(o);
        if (it.seen[o] && kinds && (a->from_file || !((kinds >> kind) & 1)))
            return cs_cli_usage_error("surface", "option '--%s' does not apply to %s%s", cs_surface_options[o].name,
                                      a->from_file ? "a surface file" : "kind ", a->from_file ? "" : a->input);
    }
    if (!a->from_file && !a->output) return cs_cli_usage_error("surface", "missing the surface file (-o SURFACE.json)");
    if (a->from_file && !a->output && !a->obj)
        return cs_cli_usage_error("surface", "nothing to write: give -o COPY.json or --obj MESH.obj");
    if (it.seen[S_CELLS] && !a->obj) return cs_cli_usage_error("surface", "option '--obj-cells' needs '--obj'");
    const cs_cli_file files[] = {{a->from_file ? a->input : NULL, "surface", false}, {a->output, "-o", true},
                                 {a->obj, "--obj", true}};
    return cs_cli_distinct("surface", 3, files) ? CS_EXIT_OK : CS_EXIT_USAGE;
}

static int run(const surface_args *a, int argc, char **argv)
{
    cs_error err;
    cs_error_clear(&err);
    double fit_error = 0;
    cs_surface *s = a->from_file ? cs_surface_load(a->input, &err) : cs_surface_shape(&a->shape, &fit_error, &err);
    if (!s) {
        if (!a->from_file && err.status == CS_ERR_INVALID) return cs_cli_usage_error("surface", "%s", err.message);
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    static const char *const outputs[] = {"-o", "--output", "--obj", "--obj-cells", NULL};
    char *desc = cs_cli_command_line("surface", argc, argv, outputs);
    cs_status st = CS_OK;
    if (a->output)
        st = cs_surface_write(s, a->name ? a->name : (a->from_file ? NULL : a->input),
                              a->description ? a->description : (a->from_file ? NULL : desc), a->output, &err);
    cs_trimesh *m = NULL;
    if (st == CS_OK && a->obj) {
        m = cs_surface_mesh(s, a->cells, a->cells, &err);
        st = m ? cs_trimesh_write_obj(m, a->obj, &err) : err.status;
    }
    int code = CS_EXIT_OK;
    if (st != CS_OK) {
        cs_cli_error("%s", err.message);
        code = cs_cli_exit_code(st);
    } else {
        double lo[3], hi[3];
        cs_surface_bbox(s, lo, hi);
        char fit[64] = "";
        bool fitted = !a->from_file && (a->shape.kind == CS_SURFACE_DOME || a->shape.kind == CS_SURFACE_BUMPS);
        if (!a->from_file) snprintf(fit, sizeof fit, fitted ? ", fit error %.3g m" : ", exact", fit_error);
        fprintf(stderr, "surface: %s: %lld x %lld control points, degree %d x %d%s%s, area %.6g m^2, "
                "control box [%.4g, %.4g] x [%.4g, %.4g] x [%.4g, %.4g] m%s%s\n", a->input,
                (long long)cs_surface_ncontrol(s, 0), (long long)cs_surface_ncontrol(s, 1), cs_surface_degree(s, 0),
                cs_surface_degree(s, 1), cs_surface_weights(s) ? ", rational" : "", fit, cs_surface_area(s), lo[0],
                hi[0], lo[1], hi[1], lo[2], hi[2], a->output ? " -> " : "", a->output ? a->output : "");
        if (m)
            fprintf(stderr, "surface: mesh %lld vertices, %lld triangles (%d x %d cells) -> %s\n",
                    (long long)cs_trimesh_nvertices(m), (long long)cs_trimesh_ntriangles(m), a->cells, a->cells, a->obj);
    }
    cs_trimesh_destroy(&m);
    cs_surface_destroy(&s);
    cs_free(desc);
    return code;
}

int cs_cmd_surface(int argc, char **argv)
{
    surface_args a;
    memset(&a, 0, sizeof a);
    a.shape = cs_surface_shape_def_default(CS_SURFACE_DOME);
    a.cells = 32;
    int code = parse(argc, argv, &a);
    if (code == CS_EXIT_OK) code = run(&a, argc, argv);
    return code < 0 ? CS_EXIT_OK : code;
}
