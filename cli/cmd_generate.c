/* `cshell generate`: a design (cshell.design/1) from a topology family (lattice, rhombic
 * lattice, annulus, ring of copied curves) and a list of planar and topology edits applied in
 * order (docs/cli.md). The family options and the edit language belong to the library
 * (include/cshell/design_family_def.h, include/cshell/design_edit.h); this file reads the
 * command line, prints the opening-angle distribution of the result (thesis §4.4) and writes the
 * file atomically. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "commands.h"

#define CS_GEN_MAX_EDITS 64

static const char cs_generate_help[] =
    "usage: cshell generate FAMILY [options] [--edit EDIT ...] -o DESIGN.json\n\n"
    "Generate a C-shell design (cshell.design/1) from a topology family, apply the edits in\n"
    "order, print the opening-angle distribution (min, max, range, histogram) to stderr and\n"
    "write the design atomically (it is read back first: `cshell layout` and `cshell deploy`\n"
    "accept it). Lengths in metres unless marked, angles in degrees.\n\n"
    "families:\n"
    "  lattice    rectangular cells: rows (family A) and columns (B) of an nx x ny grid\n"
    "  rhombic    rhombic cells: curves along the two diagonals of the grid (joints at i+j even)\n"
    "  annulus    polar lattice: closed rings (A) and radial curves (B), or spirals\n"
    "  ring       one curve r(s), theta(s) copied --copies times, crossed by its mirror copies\n\n"
    "lattice, rhombic:\n"
    "      --nx N, --ny N        grid points, default 6 x 6 (>= 2)\n"
    "      --dx M, --dy M        spacing, default 0.1\n"
    "      --rotation DEG        rotation about the grid centre (with --origin: about\n"
    "                            grid point (0, 0)), default 0\n"
    "      --origin X,Y          position of grid point (0, 0) (default: grid centred on 0)\n"
    "annulus:\n"
    "      --nangular N          joints per ring, default 12 (>= 3, even with --rhombic)\n"
    "      --nrings N            rings, default 4 (>= 2)\n"
    "      --r-inner M, --r-outer M   radii, default 0.15, 0.3\n"
    "      --rhombic             spiral curves between the rings (rhombic cells)\n"
    "      --closed              closed rings without a seam (the default)\n"
    "      --seam                rings cut at a seam between the last and the first joint (as\n"
    "                            designs before closed rings), with free stubs there\n"
    "      --seam-stub F         with --seam (implied): the stubs as a fraction of the seam arc in\n"
    "                            [0, 0.5), default 0.25 (0: none)\n"
    "      --polar-edit EDIT     edit of the polar rectangle (theta, rho) in [0, 360) x [0, 1]\n"
    "                            (rho = (r - r_inner)/(r_outer - r_inner)), repeated, applied in\n"
    "                            order before mapping to r(rho) (cos theta, sin theta); periodic in\n"
    "                            theta (the seam stays consistent), with or without --rhombic:\n"
    "        rbf:strength=S,extent=E[,theta=DEG,rho=R]  Gaussian point at (theta, rho) (default 0, 0),\n"
    "                            S and E in rectangle units (theta in radians): S > 0 repels\n"
    "        profile:power=P     rho -> rho^P (radial profile; 1 linear)\n"
    "        twist:angle=DEG     theta -> theta + DEG rho (radial curves become spirals)\n"
    "ring:\n"
    "      --copies N            copies of the curve, default 8 (>= 2)\n"
    "      --r-inner M, --r-outer M   radii, default 0.1, 0.3\n"
    "      --twist DEG           theta(1) - theta(0), default 90\n"
    "      --power P             theta(s) = twist s^P, default 1 (> 0)\n\n"
    "design (every family):\n"
    "      --control-points K    k per segment, default 1 (0 to 100)\n"
    "      --edges-per-segment N linkage edges per segment, default 8 (5 to 10000)\n"
    "      --young GPA           Young's modulus, default 26 (GFRP)\n"
    "      --poisson NU          Poisson ratio in (-1, 0.5), default 0.28\n"
    "      --density KG_M3       default 1900\n"
    "      --width MM            in-plane beam width, default 10\n"
    "      --thickness MM        sheet thickness, default 1.5\n"
    "      --name TEXT           default the family; --description TEXT default the command\n"
    "      --deploy-angle DEG    deployment defaults of the file (--deploy-delta DEG,\n"
    "      --deploy-steps K       --deploy-steps K): what `cshell deploy` uses without options\n"
    "      --deploy-up, --deploy-down   the side the design buckles to when deployed (the file's\n"
    "                            perturbation, as deploy --up/--down); default none: the side of\n"
    "                            lower energy\n"
    "      --bins N              histogram bins over [0, 180), default 18\n\n"
    "edits (--edit KIND:key=value,..., repeated, applied in order; lists are comma separated):\n"
    "  mobius:height=H,rx=DEG,ry=DEG[,radius=R,cx=X,cy=Y]\n"
    "        Moebius transform: sphere centre (cx, cy, height), radius R (default the layout's\n"
    "        bounding box centre and half diagonal), rotated about x then y\n"
    "  harmonic:polygon=x1,y1;x2,y2;...[,weights=cotan|meanvalue]\n"
    "        harmonic map onto a counter-clockwise polygon (lattice families only)\n"
    "  bff:[shape=disk] | bff:corners=n1,n2,...[,angles=a1,a2,...] | bff:scale=U[,gradient=GX,GY]\n"
    "        Boundary First Flattening (lattice families only): a disk; a polygon with corners at\n"
    "        the listed boundary nodes (turning angles in degrees, default equal, sum 360);\n"
    "        or boundary log scale factor u = U + GX x + GY y\n"
    "  rbf:strength=S,extent=E[,x=X,y=Y]\n"
    "        Gaussian radial displacement about (X, Y) (default 0, 0): S > 0 repels, < 0 attracts\n"
    "  drop-long:length=L   drop segments with chord longer than L\n"
    "  remove:nodes=i,j,... remove nodes (indices of the layout at that edit)\n\n"
    "composition (every family; after the edits):\n"
    "      --compose-with FILE   a second design (cshell.design/1, e.g. from generate): cut both\n"
    "                            along --cut, merge the nodes that meet on it and continue the\n"
    "                            curves of the same family across (cs_layout_compose)\n"
    "      --cut X,Y,DX,DY       the cut line through (X, Y) along (DX, DY): this layout keeps the\n"
    "                            left side, FILE the right side (required with --compose-with)\n"
    "      --cut-tol M           nodes within M of the line are on it and merge within M, default 1e-6\n\n"
    "other options:\n"
    "  -o, --output FILE         the design file (required)\n"
    "  -h, --help                show this help\n\n"
    "exit codes: 0 success, 2 usage error (unknown family, option or edit key, bad value,\n"
    "parameters that give no valid design, or an invalid --compose-with design), 4 a file could\n"
    "not be read (--compose-with) or written, 6 internal error.\n";

enum { O_OUTPUT, O_NX, O_NY, O_DX, O_DY, O_ROTATION, O_ORIGIN, O_NANGULAR, O_NRINGS, O_RIN, O_ROUT, O_RHOMBIC,
       O_SEAM, O_CLOSED, O_SEAMED, O_COPIES, O_TWIST, O_POWER, O_K, O_EDGES, O_YOUNG, O_POISSON, O_DENSITY, O_WIDTH, O_THICKNESS,
       O_NAME, O_DESCRIPTION, O_DANGLE, O_DDELTA, O_DSTEPS, O_DUP, O_DDOWN, O_BINS, O_EDIT, O_POLAR, O_COMPOSE, O_CUT, O_CUTTOL,
       O_HELP, O_COUNT };

/* The family options (O_NX ... O_K, O_POLAR) are read by cs_family_def_set under these names. */
static const cs_cli_option cs_gen_options[] = {
    [O_OUTPUT] = {"output", 'o', true},     [O_NX] = {"nx", 0, true},
    [O_NY] = {"ny", 0, true},               [O_DX] = {"dx", 0, true},
    [O_DY] = {"dy", 0, true},               [O_ROTATION] = {"rotation", 0, true},
    [O_ORIGIN] = {"origin", 0, true},       [O_NANGULAR] = {"nangular", 0, true},
    [O_NRINGS] = {"nrings", 0, true},       [O_RIN] = {"r-inner", 0, true},
    [O_ROUT] = {"r-outer", 0, true},        [O_RHOMBIC] = {"rhombic", 0, false},
    [O_SEAM] = {"seam-stub", 0, true},      [O_CLOSED] = {"closed", 0, false},
    [O_SEAMED] = {"seam", 0, false},        [O_COPIES] = {"copies", 0, true},
    [O_TWIST] = {"twist", 0, true},         [O_POWER] = {"power", 0, true},
    [O_K] = {"control-points", 0, true},    [O_EDGES] = {"edges-per-segment", 0, true},
    [O_YOUNG] = {"young", 0, true},         [O_POISSON] = {"poisson", 0, true},
    [O_DENSITY] = {"density", 0, true},     [O_WIDTH] = {"width", 0, true},
    [O_THICKNESS] = {"thickness", 0, true}, [O_NAME] = {"name", 0, true},
    [O_DESCRIPTION] = {"description", 0, true}, [O_DANGLE] = {"deploy-angle", 0, true},
    [O_DDELTA] = {"deploy-delta", 0, true}, [O_DSTEPS] = {"deploy-steps", 0, true},
    [O_DUP] = {"deploy-up", 0, false},      [O_DDOWN] = {"deploy-down", 0, false},
    [O_BINS] = {"bins", 0, true},           [O_EDIT] = {"edit", 0, true, true},
    [O_POLAR] = {"polar-edit", 0, true, true},    [O_COMPOSE] = {"compose-with", 0, true},
    [O_CUT] = {"cut", 0, true},             [O_CUTTOL] = {"cut-tol", 0, true},
    [O_HELP] = {"help", 'h', false},        {NULL, 0, false},
};

typedef struct cs_gen_args {
    const char *family_name, *output, *name, *description;
    cs_family_def family;
    int edges, bins, dsteps;
    double young_gpa, poisson, density, width_mm, thickness_mm, dangle, ddelta;
    int nedits;
    cs_edit edits[CS_GEN_MAX_EDITS];
    const char *edit_specs[CS_GEN_MAX_EDITS]; /* as given, for messages */
    const char *compose_with;
    cs_compose_def compose;
    int used[O_COUNT];
} cs_gen_args;

/* Usage error for a library report; returns CS_EXIT_USAGE. */
static int cs_gen_usage(const cs_error *err) { return cs_cli_usage_error("generate", "%s", err->message); }

/* A failed library call: usage error for invalid parameters, else the status's exit code. */
static int cs_gen_failure(cs_status st, const cs_error *err)
{
    if (st == CS_ERR_INVALID) return cs_gen_usage(err);
    cs_cli_error("generate: %s", err->message);
    return cs_cli_exit_code(st);
}

/* ---------------------------------------------------------------------------------- */
/* Options */

/* A number in the open interval (lo, hi) for option opt. */
static bool cs_gen_open(const char *opt, const char *arg, double lo, double hi, double *out)
{
    return cs_cli_number("generate", opt, arg, lo, hi, true, out);
}

static bool cs_gen_edit(cs_gen_args *a, const char *spec)
{
    if (a->nedits >= CS_GEN_MAX_EDITS) {
        cs_cli_usage_error("generate", "option '--edit': at most %d edits", CS_GEN_MAX_EDITS);
        return false;
    }
    cs_error err;
    cs_error_clear(&err);
    if (cs_edit_parse(spec, &a->edits[a->nedits], &err) != CS_OK) {
        cs_cli_usage_error("generate", "option '--edit' '%s': %s", spec, err.message);
        return false;
    }
    a->edit_specs[a->nedits++] = spec;
    return true;
}

static bool cs_gen_cut(cs_gen_args *a, const char *value)
{
    double c[4];
    int64_t nc = 0;
    if (!cs_parse_double_list(value, c, 4, &nc) || nc != 4 || !(hypot(c[2], c[3]) > 0)) {
        cs_cli_usage_error("generate", "option '--cut': '%s' is not X,Y,DX,DY with a nonzero direction", value);
        return false;
    }
    a->compose.point[0] = c[0], a->compose.point[1] = c[1], a->compose.direction[0] = c[2], a->compose.direction[1] = c[3];
    return true;
}

/* Apply one option (not a family option); false after a usage error. */
static bool cs_gen_design_option(cs_gen_args *a, int k, const char *value)
{
    switch (k) {
    case O_OUTPUT: a->output = value; return true;
    case O_EDGES: return cs_cli_int("generate", "edges-per-segment", value, 5, 10000, &a->edges);
    case O_YOUNG: return cs_cli_positive("generate", "young", value, &a->young_gpa);
    case O_POISSON: return cs_gen_open("poisson", value, -1, 0.5, &a->poisson);
    case O_DENSITY: return cs_cli_positive("generate", "density", value, &a->density);
    case O_WIDTH: return cs_cli_positive("generate", "width", value, &a->width_mm);
    case O_THICKNESS: return cs_cli_positive("generate", "thickness", value, &a->thickness_mm);
    case O_NAME: a->name = value; return true;
    case O_DESCRIPTION: a->description = value; return true;
    case O_DANGLE: return cs_gen_open("deploy-angle", value, 0, 180, &a->dangle);
    case O_DDELTA: return cs_gen_open("deploy-delta", value, -180, 180, &a->ddelta);
    case O_DSTEPS: return cs_cli_int("generate", "deploy-steps", value, 1, 100000, &a->dsteps);
    case O_DUP: case O_DDOWN: return true; /* the side: cs_gen_side */
    case O_BINS: return cs_cli_int("generate", "bins", value, 1, 360, &a->bins);
    case O_EDIT: return cs_gen_edit(a, value);
    case O_COMPOSE: a->compose_with = value; return true;
    case O_CUT: return cs_gen_cut(a, value);
    case O_CUTTOL: return cs_cli_positive("generate", "cut-tol", value, &a->compose.tol);
    }
    return false;
}

static bool cs_gen_option(cs_gen_args *a, int k, const char *value)
{
    const char *name = cs_gen_options[k].name;
    if (!cs_family_option_kinds(name)) return cs_gen_design_option(a, k, value);
    cs_error err;
    cs_error_clear(&err);
    if (cs_family_def_set(&a->family, name, value, &err) == CS_OK) return true;
    cs_gen_usage(&err);
    return false;
}

static int cs_gen_family(cs_gen_args *a, const char *value)
{
    if (a->family_name) return cs_cli_usage_error("generate", "unexpected argument '%s'", value);
    a->family_name = value;
    cs_error err;
    cs_error_clear(&err);
    return cs_family_kind_parse(value, &a->family.kind, &err) == CS_OK ? CS_EXIT_OK : cs_gen_usage(&err);
}

/* The rules between options, once all are read. */
static int cs_gen_check(const cs_gen_args *a)
{
    if (!a->family_name) return cs_cli_usage_error("generate", "missing the family (lattice, rhombic, annulus or ring)");
    for (int o = 0; o < O_COUNT; ++o) {
        unsigned kinds = cs_family_option_kinds(cs_gen_options[o].name);
        if (a->used[o] && kinds && !((kinds >> a->family.kind) & 1))
            return cs_cli_usage_error("generate", "option '--%s' does not apply to family '%s'", cs_gen_options[o].name,
                                      a->family_name);
    }
    if (!a->output) return cs_cli_usage_error("generate", "missing the design file (-o DESIGN.json)");
    if (a->used[O_DANGLE] && a->used[O_DDELTA])
        return cs_cli_usage_error("generate", "give at most one of '--deploy-angle' and '--deploy-delta'");
    if (a->used[O_DUP] && a->used[O_DDOWN])
        return cs_cli_usage_error("generate", "give at most one of '--deploy-up' and '--deploy-down'");
    if (a->compose_with && !a->used[O_CUT])
        return cs_cli_usage_error("generate", "option '--compose-with' needs '--cut X,Y,DX,DY'");
    if (!a->compose_with && (a->used[O_CUT] || a->used[O_CUTTOL]))
        return cs_cli_usage_error("generate", "options '--cut' and '--cut-tol' need '--compose-with'");
    return CS_EXIT_OK;
}

/* Parse the command line: CS_EXIT_OK to go on, -1 after --help, else a usage exit code. */
static int cs_gen_parse(int argc, char **argv, cs_gen_args *a)
{
    cs_cli_args it;
    cs_cli_args_init(&it, "generate", argc, argv);
    const char *value = NULL;
    int k, code = CS_EXIT_OK;
    while (code == CS_EXIT_OK && (k = cs_cli_next(&it, cs_gen_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) return CS_EXIT_USAGE;
        if (k == O_HELP) {
            fputs(cs_generate_help, stdout);
            return -1;
        }
        if (k == CS_CLI_POSITIONAL) code = cs_gen_family(a, value);
        else if (a->used[k]++, !cs_gen_option(a, k, value)) code = CS_EXIT_USAGE; /* repeats: cs_cli_next */
    }
    return code == CS_EXIT_OK ? cs_gen_check(a) : code;
}

/* ---------------------------------------------------------------------------------- */
/* The layout: family, edits, composition */

/* Apply edit e to L. Returns an exit code. */
static int cs_gen_apply(cs_layout *L, const cs_gen_args *a, int e)
{
    cs_error err;
    cs_error_clear(&err);
    cs_status st = cs_edit_apply(L, &a->edits[e], &err);
    if (st == CS_OK) return CS_EXIT_OK;
    if (st == CS_ERR_INVALID || st == CS_ERR_NUMERIC)
        return cs_cli_usage_error("generate", "option '--edit' '%s': %s", a->edit_specs[e], err.message);
    cs_cli_error("generate: %s: %s", a->edit_specs[e], err.message);
    return cs_cli_exit_code(st);
}

/* The layout of the second design of --compose-with (its curve families from the file). */
static cs_status cs_gen_compose_part(const cs_design_file *f, cs_layout *B, cs_error *err)
{
    cs_design *d = cs_design_file_design(f);
    int64_t nc = cs_design_ncurves(d);
    int *fam = cs_malloc(sizeof(int) * (size_t)(nc + 1));
    if (!fam) return cs_error_set(err, CS_ERR_NOMEM, "generate: out of memory");
    for (int64_t c = 0; c < nc; ++c) fam[c] = cs_design_file_family(f, c);
    cs_status st = cs_layout_from_design(d, cs_design_file_q(f), fam, B, err);
    cs_free(fam);
    return st;
}

/* Compose L (left of the cut) with the design file (right of it). Returns an exit code. */
static int cs_gen_compose(const cs_gen_args *a, cs_layout *L)
{
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_load(a->compose_with, &err);
    if (!f) {
        if (err.status == CS_ERR_INVALID || err.status == CS_ERR_PARSE)
            return cs_cli_usage_error("generate", "option '--compose-with': %s", err.message);
        cs_cli_error("%s", err.message);
        return cs_cli_exit_code(err.status);
    }
    cs_layout B, C;
    memset(&B, 0, sizeof B), memset(&C, 0, sizeof C);
    cs_status st = cs_gen_compose_part(f, &B, &err);
    if (st == CS_OK) st = cs_layout_compose(L, &B, &a->compose, &C, &err);
    cs_layout_free(&B);
    cs_design_file_destroy(&f);
    if (st == CS_OK) {
        cs_layout_free(L);
        *L = C;
        return CS_EXIT_OK;
    }
    if (st == CS_ERR_INVALID) return cs_cli_usage_error("generate", "option '--compose-with': %s", err.message);
    cs_cli_error("generate: %s", err.message);
    return cs_cli_exit_code(st);
}

/* The family's layout with the edits applied in order, then the composition. */
static int cs_gen_build(const cs_gen_args *a, cs_layout *L)
{
    cs_error err;
    cs_error_clear(&err);
    cs_status st = cs_family_layout(&a->family, L, &err);
    int code = st == CS_OK ? CS_EXIT_OK : cs_gen_failure(st, &err);
    for (int e = 0; code == CS_EXIT_OK && e < a->nedits; ++e) code = cs_gen_apply(L, a, e);
    if (code == CS_EXIT_OK && a->compose_with) code = cs_gen_compose(a, L);
    return code;
}

/* ---------------------------------------------------------------------------------- */
/* Outputs */

/* The rotation order a ring keeps through its edits (its copies about the origin; design optimization
 * then varies one copy), or 0 (other families, or edits that broke it). */
static int64_t cs_gen_rotations(const cs_gen_args *a, const cs_layout *L)
{
    if (a->family.kind != CS_FAMILY_RING) return 0;
    cs_design_def def = cs_design_def_default();
    def.nnodes = L->nnodes, def.ncurves = L->ncurves, def.curves = L->curves, def.control_points = L->control_points;
    cs_design *d = cs_design_create(&def, NULL);
    double *q = d ? cs_calloc((size_t)cs_design_nvars(d), sizeof(double)) : NULL, centre[2] = {0, 0}, span = 0;
    int64_t n = 0;
    if (q) {
        memcpy(q, L->xy, sizeof(double) * 2 * (size_t)L->nnodes);
        if (L->control_points > 0)
            memcpy(q + 2 * L->nnodes, L->offsets, sizeof(double) * (size_t)(cs_design_nvars(d) - 2 * L->nnodes));
        for (int64_t i = 0; i < 2 * L->nnodes; ++i) span = fmax(span, fabs(q[i]));
        cs_design_symmetry *s = cs_design_symmetry_detect(d, q, a->family.ncopies, centre, 1e-9 * span, NULL);
        n = s ? a->family.ncopies : 0;
        cs_design_symmetry_destroy(&s);
    }
    cs_free(q);
    cs_design_destroy(&d);
    return n;
}

/* The side the file makes `cshell deploy` buckle to (its deployment "perturbation"): 1/1000 of
 * the layout's diagonal, as `deploy --up/--down` on a file without one, with the sign given;
 * 0 (left out: the side of lower energy) without --deploy-up/--deploy-down. */
static double cs_gen_side(const cs_gen_args *a, const cs_layout *L)
{
    if (!a->used[O_DUP] && !a->used[O_DDOWN]) return 0;
    double p = CS_SIDE_BUMP * cs_xy_bounds(L->nnodes, L->xy, 2, NULL, NULL);
    return a->used[O_DUP] ? p : -p;
}

/* The design file's text in *text, read back by the design reader before anything is printed
 * or written. Returns an exit code. */
static int cs_gen_text(const cs_gen_args *a, const cs_layout *L, const char *desc, char **text)
{
    cs_error err;
    cs_error_clear(&err);
    cs_design_write_def w = cs_design_write_def_default();
    w.name = a->name ? a->name : a->family_name;
    w.description = a->description ? a->description : desc;
    w.E = a->young_gpa * 1e9, w.nu = a->poisson, w.density = a->density;
    w.width = a->width_mm * 1e-3, w.height = a->thickness_mm * 1e-3;
    w.control_points = L->control_points, w.edges_per_segment = a->edges;
    w.nnodes = L->nnodes, w.xy = L->xy, w.ncurves = L->ncurves, w.curves = L->curves;
    w.offsets = L->control_points > 0 ? L->offsets : NULL;
    w.deploy_angle_deg = a->dangle, w.deploy_delta_deg = a->ddelta, w.deploy_steps = a->dsteps;
    w.deploy_perturbation = cs_gen_side(a, L);
    w.symmetry_rotations = cs_gen_rotations(a, L);
    *text = cs_design_file_format_text(&w, &err);
    cs_design_file *f = *text ? cs_design_file_parse(*text, a->output, &err) : NULL;
    int code = CS_EXIT_OK;
    if (!f) {
        if (err.status == CS_ERR_INVALID || err.status == CS_ERR_PARSE)
            code = cs_cli_usage_error("generate", "the generated design does not load: %s", err.message);
        else {
            cs_cli_error("generate: %s", err.message);
            code = cs_cli_exit_code(err.status);
        }
    }
    cs_design_file_destroy(&f);
    return code;
}

/* The histogram lines between the first and the last non-empty bin. The angles are binned in
 * degrees with a 0.001 deg tolerance: a right angle computed as 89.9999 (the sampled tangents,
 * the solves of the maps) counts as 90. */
static void cs_gen_histogram(cs_angle_stats *s)
{
    const double deg = 180 / CS_PI, w = 180.0 / (double)s->nbins;
    memset(s->hist, 0, sizeof(int64_t) * (size_t)s->nbins);
    for (int64_t j = 0; j < s->njoints; ++j) {
        int64_t bin = (int64_t)floor((s->angles[j] * deg + 1e-3) / w);
        s->hist[bin < 0 ? 0 : (bin >= s->nbins ? s->nbins - 1 : bin)]++;
    }
    int64_t lo = 0, hi = s->nbins - 1, top = 1;
    while (lo < hi && s->hist[lo] == 0) ++lo;
    while (hi > lo && s->hist[hi] == 0) --hi;
    for (int64_t b = 0; b < s->nbins; ++b) top = s->hist[b] > top ? s->hist[b] : top;
    for (int64_t b = lo; b <= hi; ++b) {
        int bar = (int)((40 * s->hist[b] + top - 1) / top);
        fprintf(stderr, "generate:   [%6.1f, %6.1f) deg %6" PRId64 " %.*s\n", (double)b * w, (double)(b + 1) * w,
                s->hist[b], bar, "########################################");
    }
}

/* The opening-angle summary and histogram on stderr. */
static int cs_gen_angles(const cs_gen_args *a, const cs_layout *L)
{
    cs_design_def opt = cs_design_def_default();
    opt.edges_per_segment = a->edges, opt.oversample = 8;
    cs_angle_stats s;
    cs_error err;
    cs_error_clear(&err);
    cs_status st = cs_layout_opening_angles(L, &opt, a->bins, &s, &err);
    if (st != CS_OK) {
        if (st == CS_ERR_INVALID) return cs_cli_usage_error("generate", "the generated layout is not a valid design: %s", err.message);
        cs_cli_error("generate: %s", err.message);
        return cs_cli_exit_code(st);
    }
    const double deg = 180 / CS_PI;
    if (s.njoints == 0) {
        fprintf(stderr, "generate: opening angles: no joints\n");
    } else {
        fprintf(stderr, "generate: opening angles: %" PRId64 " joints, min %.2f, max %.2f, range %.2f, mean %.2f deg\n",
                s.njoints, s.min * deg, s.max * deg, s.range * deg, s.mean * deg);
        cs_gen_histogram(&s);
    }
    cs_angle_stats_free(&s);
    return CS_EXIT_OK;
}

/* The summary line: nodes, joints (nodes on two curves), free ends, curves, segments. */
static void cs_gen_summary(const cs_gen_args *a, const cs_layout *L)
{
    int64_t free_ends = L->nnodes;
    int64_t *cnt = cs_calloc((size_t)L->nnodes + 1, sizeof(int64_t));
    if (cnt) {
        for (int64_t i = 0; i < L->curve_start[L->ncurves]; ++i) ++cnt[L->curve_nodes[i]];
        free_ends = 0;
        for (int64_t i = 0; i < L->nnodes; ++i) free_ends += cnt[i] == 1;
        cs_free(cnt);
    }
    fprintf(stderr, "generate: %s: %" PRId64 " nodes (%" PRId64 " joints, %" PRId64 " free ends), %" PRId64
            " curves, %" PRId64 " segments, k = %" PRId64 " -> %s\n", a->family_name, L->nnodes,
            L->nnodes - free_ends, free_ends, L->ncurves, cs_layout_nsegments(L), L->control_points, a->output);
}

/* Build, check, print and write. Returns an exit code. */
static int cs_gen_run(const cs_gen_args *a, int argc, char **argv)
{
    cs_layout L;
    memset(&L, 0, sizeof L);
    static const char *const outputs[] = {"-o", "--output", NULL};
    char *desc = a->description ? NULL : cs_cli_command_line("generate", argc, argv, outputs), *text = NULL;
    int code = cs_gen_build(a, &L);
    if (code == CS_EXIT_OK) code = cs_gen_text(a, &L, desc, &text);
    if (code == CS_EXIT_OK) code = cs_gen_angles(a, &L);
    if (code == CS_EXIT_OK) {
        cs_error err;
        cs_error_clear(&err);
        cs_status st = cs_write_file_atomic(a->output, text, strlen(text), &err);
        if (st != CS_OK) {
            cs_cli_error("%s", err.message);
            code = cs_cli_exit_code(st);
        } else {
            cs_gen_summary(a, &L);
        }
    }
    cs_free(text);
    cs_free(desc);
    cs_layout_free(&L);
    return code;
}

static void cs_gen_args_init(cs_gen_args *a)
{
    a->family = cs_family_def_default(CS_FAMILY_LATTICE);
    a->edges = 8, a->bins = 18;
    a->young_gpa = 26, a->poisson = 0.28, a->density = 1900, a->width_mm = 10, a->thickness_mm = 1.5;
    a->dangle = NAN, a->ddelta = NAN;
    a->compose = cs_compose_def_default();
}

int cs_cmd_generate(int argc, char **argv)
{
    cs_gen_args *a = cs_calloc(1, sizeof *a);
    if (!a) {
        cs_cli_error("generate: out of memory");
        return CS_EXIT_INTERNAL;
    }
    cs_gen_args_init(a);
    int code = cs_gen_parse(argc, argv, a);
    if (code == CS_EXIT_OK) code = cs_gen_run(a, argc, argv);
    for (int e = 0; e < a->nedits; ++e) cs_edit_free(&a->edits[e]);
    cs_family_def_free(&a->family);
    cs_free(a);
    return code < 0 ? CS_EXIT_OK : code;
}
