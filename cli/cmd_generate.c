/* `cshell generate`: a design (cshell.design/1) from a topology family (lattice, rhombic
 * lattice, annulus, ring of copied curves) and a list of planar and topology edits applied in
 * order (docs/cli.md; the library: include/cshell/design_family.h). Prints the opening-angle
 * distribution of the result (thesis §4.4) and writes the file atomically. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/design_family.h"
#include "cshell/design_format.h"
#include "cshell/io.h"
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
    "  annulus    polar lattice: rings (A, cut at a seam) and radial curves (B), or spirals\n"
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
    "      --seam-stub F         free ends at the seam, fraction of its arc in [0, 0.5), default 0.25\n"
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
    "or parameters that give no valid design), 4 file not writable, 6 internal error.\n";

enum { F_LAT = 1, F_RHO = 2, F_ANN = 4, F_RING = 8, F_GRID = F_LAT | F_RHO, F_RADII = F_ANN | F_RING, F_ALL = 15 };

enum { O_OUTPUT, O_NX, O_NY, O_DX, O_DY, O_ROTATION, O_ORIGIN, O_NANGULAR, O_NRINGS, O_RIN, O_ROUT, O_RHOMBIC,
       O_SEAM, O_COPIES, O_TWIST, O_POWER, O_K, O_EDGES, O_YOUNG, O_POISSON, O_DENSITY, O_WIDTH, O_THICKNESS,
       O_NAME, O_DESCRIPTION, O_DANGLE, O_DDELTA, O_DSTEPS, O_BINS, O_EDIT, O_POLAR, O_COMPOSE, O_CUT, O_CUTTOL,
       O_HELP, O_COUNT };

static const cs_cli_option cs_gen_options[] = {
    [O_OUTPUT] = {"output", 'o', true},     [O_NX] = {"nx", 0, true},
    [O_NY] = {"ny", 0, true},               [O_DX] = {"dx", 0, true},
    [O_DY] = {"dy", 0, true},               [O_ROTATION] = {"rotation", 0, true},
    [O_ORIGIN] = {"origin", 0, true},       [O_NANGULAR] = {"nangular", 0, true},
    [O_NRINGS] = {"nrings", 0, true},       [O_RIN] = {"r-inner", 0, true},
    [O_ROUT] = {"r-outer", 0, true},        [O_RHOMBIC] = {"rhombic", 0, false},
    [O_SEAM] = {"seam-stub", 0, true},      [O_COPIES] = {"copies", 0, true},
    [O_TWIST] = {"twist", 0, true},         [O_POWER] = {"power", 0, true},
    [O_K] = {"control-points", 0, true},    [O_EDGES] = {"edges-per-segment", 0, true},
    [O_YOUNG] = {"young", 0, true},         [O_POISSON] = {"poisson", 0, true},
    [O_DENSITY] = {"density", 0, true},     [O_WIDTH] = {"width", 0, true},
    [O_THICKNESS] = {"thickness", 0, true}, [O_NAME] = {"name", 0, true},
    [O_DESCRIPTION] = {"description", 0, true}, [O_DANGLE] = {"deploy-angle", 0, true},
    [O_DDELTA] = {"deploy-delta", 0, true}, [O_DSTEPS] = {"deploy-steps", 0, true},
    [O_BINS] = {"bins", 0, true},           [O_EDIT] = {"edit", 0, true},
    [O_POLAR] = {"polar-edit", 0, true},    [O_COMPOSE] = {"compose-with", 0, true},
    [O_CUT] = {"cut", 0, true},             [O_CUTTOL] = {"cut-tol", 0, true},
    [O_HELP] = {"help", 'h', false},        {NULL, 0, false},
};

/* The families each option applies to. */
static const int cs_gen_option_families[O_COUNT] = {
    [O_OUTPUT] = F_ALL, [O_NX] = F_GRID,  [O_NY] = F_GRID,  [O_DX] = F_GRID,     [O_DY] = F_GRID,
    [O_ROTATION] = F_GRID, [O_ORIGIN] = F_GRID, [O_NANGULAR] = F_ANN, [O_NRINGS] = F_ANN, [O_RIN] = F_RADII,
    [O_ROUT] = F_RADII, [O_RHOMBIC] = F_ANN, [O_SEAM] = F_ANN, [O_COPIES] = F_RING, [O_TWIST] = F_RING,
    [O_POWER] = F_RING, [O_K] = F_ALL, [O_EDGES] = F_ALL, [O_YOUNG] = F_ALL, [O_POISSON] = F_ALL,
    [O_DENSITY] = F_ALL, [O_WIDTH] = F_ALL, [O_THICKNESS] = F_ALL, [O_NAME] = F_ALL, [O_DESCRIPTION] = F_ALL,
    [O_DANGLE] = F_ALL, [O_DDELTA] = F_ALL, [O_DSTEPS] = F_ALL, [O_BINS] = F_ALL, [O_EDIT] = F_ALL,
    [O_POLAR] = F_ANN, [O_COMPOSE] = F_ALL, [O_CUT] = F_ALL, [O_CUTTOL] = F_ALL, [O_HELP] = F_ALL,
};

static const struct { const char *name; int flag; } cs_gen_families[] = {
    {"lattice", F_LAT}, {"rhombic", F_RHO}, {"annulus", F_ANN}, {"ring", F_RING},
};

/* ---------------------------------------------------------------------------------- */
/* Numbers */

/* Whole string s (n chars) a finite number. */
static bool cs_gen_strtod(const char *s, size_t n, double *out)
{
    char buf[64];
    if (n == 0 || n >= sizeof buf) return false;
    memcpy(buf, s, n), buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    double v = strtod(buf, &end);
    if (end == buf || *end != '\0' || errno == ERANGE || !isfinite(v)) return false;
    *out = v;
    return true;
}

static bool cs_gen_strtoll(const char *s, size_t n, long long lo, long long hi, long long *out)
{
    char buf[32];
    if (n == 0 || n >= sizeof buf) return false;
    memcpy(buf, s, n), buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    long long v = strtoll(buf, &end, 10);
    if (end == buf || *end != '\0' || errno == ERANGE || v < lo || v > hi) return false;
    *out = v;
    return true;
}

/* A number for option opt with lo < v < hi (open: strict) or lo <= v <= hi. */
static bool cs_gen_num(const char *opt, const char *arg, double lo, double hi, bool open, double *out)
{
    double v = 0;
    if (!cs_gen_strtod(arg, strlen(arg), &v)) {
        cs_cli_usage_error("generate", "option '--%s': '%s' is not a number", opt, arg);
        return false;
    }
    if (open ? !(v > lo && v < hi) : !(v >= lo && v <= hi)) {
        if (isinf(hi)) cs_cli_usage_error("generate", "option '--%s': %s must be %s %g", opt, arg, open ? ">" : ">=", lo);
        else cs_cli_usage_error("generate", "option '--%s': %s is outside %s%g, %g%s", opt, arg, open ? "(" : "[", lo, hi,
                                open ? ")" : "]");
        return false;
    }
    *out = v;
    return true;
}

/* A comma separated list of numbers (at most max); *n gets the count. */
static bool cs_gen_list(const char *s, double *v, int max, int *n)
{
    *n = 0;
    for (const char *p = s;;) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (*n >= max || !cs_gen_strtod(p, len, &v[*n])) return false;
        ++*n;
        if (!c) return true;
        p = c + 1;
    }
}

/* ---------------------------------------------------------------------------------- */
/* Edits */

typedef enum { E_MOBIUS, E_HARMONIC, E_BFF, E_RBF, E_DROP, E_REMOVE } cs_gen_edit_kind;
static const char *const cs_gen_edit_names[] = {"mobius", "harmonic", "bff", "rbf", "drop-long", "remove"};
/* Keys of each kind (NULL-terminated). */
static const char *const cs_gen_edit_keys[][8] = {
    {"height", "rx", "ry", "radius", "cx", "cy", NULL},
    {"polygon", "weights", NULL},
    {"shape", "corners", "angles", "scale", "gradient", NULL},
    {"strength", "extent", "x", "y", NULL},
    {"length", NULL},
    {"nodes", NULL},
};

typedef struct cs_gen_edit {
    cs_gen_edit_kind kind;
    const char *spec;
    /* mobius */
    double height, rx, ry, radius, cx, cy;
    bool has_radius, has_cx, has_cy;
    /* harmonic */
    int64_t npoly;
    double *poly;
    cs_harmonic_weights weights;
    /* bff */
    int bff_mode; /* 0 disk, 1 corners, 2 scale */
    int64_t ncorners;
    int64_t *corners;
    double *angles; /* nangles (deg) or NULL */
    int64_t nangles;
    double scale, gradient[2];
    /* rbf */
    cs_rbf_point rbf;
    /* drop-long */
    double length;
    /* remove */
    int64_t nremove;
    int64_t *remove;
} cs_gen_edit;

static void cs_gen_edit_free(cs_gen_edit *e)
{
    cs_free(e->poly), cs_free(e->corners), cs_free(e->angles), cs_free(e->remove);
    memset(e, 0, sizeof *e);
}

/* Usage error about an edit: "option '--edit' 'SPEC': MESSAGE". */
static bool cs_gen_edit_error(const char *spec, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static bool cs_gen_edit_error(const char *spec, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    cs_cli_usage_error("generate", "option '--edit' '%s': %s", spec, msg);
    return false;
}

static void cs_gen_key_list(cs_gen_edit_kind k, char *buf, size_t n)
{
    buf[0] = '\0';
    for (int i = 0; cs_gen_edit_keys[k][i]; ++i) {
        size_t m = strlen(buf);
        snprintf(buf + m, n - m, "%s%s", i ? ", " : "", cs_gen_edit_keys[k][i]);
    }
}

/* Integer list "i,j,..." of node indices (>= 0). */
static bool cs_gen_node_list(const char *spec, const char *key, const char *val, int64_t **out, int64_t *n)
{
    size_t cap = 1;
    for (const char *p = val; *p; ++p) cap += *p == ',';
    *out = cs_malloc(sizeof(int64_t) * cap);
    if (!*out) return cs_gen_edit_error(spec, "out of memory");
    *n = 0;
    for (const char *p = val;;) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        long long v = 0;
        if (!cs_gen_strtoll(p, len, 0, INT64_MAX / 4, &v))
            return cs_gen_edit_error(spec, "key '%s': '%.*s' is not a node index (an integer >= 0)", key, (int)len, p);
        (*out)[(*n)++] = (int64_t)v;
        if (!c) return true;
        p = c + 1;
    }
}

/* One key=value of an edit. */
static bool cs_gen_edit_key(cs_gen_edit *e, const char *key, const char *val)
{
    const char *spec = e->spec;
    double v[2];
    int nv = 0;
#define NUMBER(dst, cond, what)                                                                         \
    do {                                                                                                \
        if (!cs_gen_strtod(val, strlen(val), &(dst)))                                                   \
            return cs_gen_edit_error(spec, "key '%s': '%s' is not a number", key, val);                 \
        if (!(cond)) return cs_gen_edit_error(spec, "key '%s': %s must be %s", key, val, what);         \
    } while (0)
    switch (e->kind) {
    case E_MOBIUS:
        if (!strcmp(key, "height")) NUMBER(e->height, 1, "");
        else if (!strcmp(key, "rx")) NUMBER(e->rx, 1, "");
        else if (!strcmp(key, "ry")) NUMBER(e->ry, 1, "");
        else if (!strcmp(key, "radius")) {
            NUMBER(e->radius, e->radius > 0, "> 0");
            e->has_radius = true;
        } else if (!strcmp(key, "cx")) {
            NUMBER(e->cx, 1, "");
            e->has_cx = true;
        } else {
            NUMBER(e->cy, 1, "");
            e->has_cy = true;
        }
        return true;
    case E_HARMONIC:
        if (!strcmp(key, "weights")) {
            if (!strcmp(val, "cotan")) e->weights = CS_HARMONIC_COTAN;
            else if (!strcmp(val, "meanvalue")) e->weights = CS_HARMONIC_MEAN_VALUE;
            else return cs_gen_edit_error(spec, "key 'weights': '%s' is neither 'cotan' nor 'meanvalue'", val);
            return true;
        } else {
            size_t cap = 1;
            for (const char *p = val; *p; ++p) cap += *p == ';';
            e->poly = cs_malloc(sizeof(double) * 2 * cap);
            if (!e->poly) return cs_gen_edit_error(spec, "out of memory");
            for (const char *p = val;;) {
                const char *c = strchr(p, ';');
                size_t len = c ? (size_t)(c - p) : strlen(p);
                char pt[160];
                if (len >= sizeof pt) return cs_gen_edit_error(spec, "key 'polygon': vertex %" PRId64 " is too long", e->npoly);
                memcpy(pt, p, len), pt[len] = '\0';
                if (!cs_gen_list(pt, v, 2, &nv) || nv != 2)
                    return cs_gen_edit_error(spec, "key 'polygon': vertex %" PRId64 " '%s' is not X,Y", e->npoly, pt);
                e->poly[2 * e->npoly] = v[0], e->poly[2 * e->npoly + 1] = v[1], ++e->npoly;
                if (!c) break;
                p = c + 1;
            }
            if (e->npoly < 3) return cs_gen_edit_error(spec, "key 'polygon': needs at least 3 vertices, got %" PRId64, e->npoly);
            double area = 0;
            for (int64_t i = 0; i < e->npoly; ++i) {
                const double *a = e->poly + 2 * i, *b = e->poly + 2 * ((i + 1) % e->npoly);
                area += a[0] * b[1] - a[1] * b[0];
            }
            if (!(area > 0)) return cs_gen_edit_error(spec, "key 'polygon': the polygon must be counter-clockwise (positive area)");
            return true;
        }
    case E_BFF:
        if (!strcmp(key, "shape")) {
            if (strcmp(val, "disk") != 0) return cs_gen_edit_error(spec, "key 'shape': '%s' is not 'disk'", val);
        } else if (!strcmp(key, "corners")) {
            if (!cs_gen_node_list(spec, key, val, &e->corners, &e->ncorners)) return false;
            if (e->ncorners < 3) return cs_gen_edit_error(spec, "key 'corners': needs at least 3 corners");
            e->bff_mode = 1;
        } else if (!strcmp(key, "angles")) {
            size_t cap = 1;
            for (const char *p = val; *p; ++p) cap += *p == ',';
            e->angles = cs_malloc(sizeof(double) * cap);
            if (!e->angles) return cs_gen_edit_error(spec, "out of memory");
            int n = 0;
            if (!cs_gen_list(val, e->angles, (int)cap, &n))
                return cs_gen_edit_error(spec, "key 'angles': '%s' is not a list of numbers (degrees)", val);
            e->nangles = n;
        } else if (!strcmp(key, "scale")) {
            NUMBER(e->scale, 1, "");
            e->bff_mode = 2;
        } else {
            if (!cs_gen_list(val, v, 2, &nv) || nv != 2) return cs_gen_edit_error(spec, "key 'gradient': '%s' is not GX,GY", val);
            e->gradient[0] = v[0], e->gradient[1] = v[1];
        }
        return true;
    case E_RBF:
        if (!strcmp(key, "strength")) NUMBER(e->rbf.strength, 1, "");
        else if (!strcmp(key, "extent")) NUMBER(e->rbf.extent, e->rbf.extent > 0, "> 0");
        else if (!strcmp(key, "x")) NUMBER(e->rbf.centre[0], 1, "");
        else NUMBER(e->rbf.centre[1], 1, "");
        return true;
    case E_DROP: NUMBER(e->length, e->length > 0, "> 0"); return true;
    case E_REMOVE: return cs_gen_node_list(spec, key, val, &e->remove, &e->nremove);
    }
#undef NUMBER
    return false;
}

/* Parse KIND[:key=value,...] (a comma-separated piece without '=' continues the last value). */
static bool cs_gen_parse_edit(const char *spec, cs_gen_edit *e)
{
    memset(e, 0, sizeof *e);
    e->spec = spec;
    const char *colon = strchr(spec, ':');
    size_t klen = colon ? (size_t)(colon - spec) : strlen(spec);
    int kind = -1;
    for (int k = 0; k < 6; ++k)
        if (strlen(cs_gen_edit_names[k]) == klen && strncmp(spec, cs_gen_edit_names[k], klen) == 0) kind = k;
    if (kind < 0)
        return cs_gen_edit_error(spec, "unknown edit '%.*s' (edits: mobius, harmonic, bff, rbf, drop-long, remove)",
                                 (int)klen, spec);
    e->kind = (cs_gen_edit_kind)kind;
    char keys[160];
    cs_gen_key_list(e->kind, keys, sizeof keys);
    /* split into key=value items */
    const char *body = colon ? colon + 1 : "";
    size_t blen = strlen(body);
    char *buf = cs_malloc(blen + 1);
    if (!buf) return cs_gen_edit_error(spec, "out of memory");
    memcpy(buf, body, blen + 1);
    bool seen[8] = {false}, ok = true;
    char *p = buf;
    if (colon && blen == 0) ok = cs_gen_edit_error(spec, "nothing after ':' (keys: %s)", keys);
    while (ok && *p) {
        /* the item ends at the first comma followed by a piece with '=' before the next comma */
        char *eq = strchr(p, '=');
        char *comma = strchr(p, ',');
        if (!eq || (comma && comma < eq)) {
            size_t n = comma ? (size_t)(comma - p) : strlen(p);
            ok = cs_gen_edit_error(spec, "'%.*s' is not key=value (keys: %s)", (int)n, p, keys);
            break;
        }
        *eq = '\0';
        char *val = eq + 1, *end = val;
        for (;;) {
            char *c = strchr(end, ',');
            if (!c) {
                end += strlen(end);
                break;
            }
            char *next_eq = strchr(c + 1, '='), *next_comma = strchr(c + 1, ',');
            if (next_eq && (!next_comma || next_eq < next_comma)) {
                end = c;
                break;
            }
            end = c + 1;
        }
        bool last = *end == '\0';
        *end = '\0';
        int ki = -1;
        for (int i = 0; cs_gen_edit_keys[e->kind][i]; ++i)
            if (!strcmp(p, cs_gen_edit_keys[e->kind][i])) ki = i;
        if (ki < 0) ok = cs_gen_edit_error(spec, "unknown key '%s' for %s (keys: %s)", p, cs_gen_edit_names[e->kind], keys);
        else if (seen[ki]) ok = cs_gen_edit_error(spec, "key '%s' given twice", p);
        else if (!*val) ok = cs_gen_edit_error(spec, "key '%s' has no value", p);
        else seen[ki] = true, ok = cs_gen_edit_key(e, p, val);
        p = last ? end : end + 1;
    }
    cs_free(buf);
    if (!ok) return false;
    /* required keys and combinations */
    switch (e->kind) {
    case E_HARMONIC:
        if (!e->poly) return cs_gen_edit_error(spec, "missing key 'polygon'");
        break;
    case E_BFF: {
        bool shape = seen[0], corners = seen[1], angles = seen[2], scale = seen[3], grad = seen[4];
        if ((shape ? 1 : 0) + (corners ? 1 : 0) + (scale ? 1 : 0) > 1)
            return cs_gen_edit_error(spec, "give one of 'shape', 'corners' and 'scale'");
        if (angles && !corners) return cs_gen_edit_error(spec, "key 'angles' needs 'corners'");
        if (grad && !scale) return cs_gen_edit_error(spec, "key 'gradient' needs 'scale'");
        if (angles) {
            if (e->nangles != e->ncorners)
                return cs_gen_edit_error(spec, "key 'angles': %" PRId64 " angles for %" PRId64 " corners", e->nangles,
                                         e->ncorners);
            double sum = 0;
            for (int64_t i = 0; i < e->ncorners; ++i) sum += e->angles[i];
            if (fabs(sum - 360) > 1e-6) return cs_gen_edit_error(spec, "key 'angles': the turning angles sum to %g, not 360", sum);
        }
        for (int64_t i = 0; i < e->ncorners; ++i)
            for (int64_t j = 0; j < i; ++j)
                if (e->corners[i] == e->corners[j])
                    return cs_gen_edit_error(spec, "key 'corners': node %" PRId64 " is listed twice", e->corners[i]);
        break;
    }
    case E_RBF:
        if (!seen[0]) return cs_gen_edit_error(spec, "missing key 'strength'");
        if (!seen[1]) return cs_gen_edit_error(spec, "missing key 'extent'");
        break;
    case E_DROP:
        if (!seen[0]) return cs_gen_edit_error(spec, "missing key 'length'");
        break;
    case E_REMOVE:
        if (!seen[0]) return cs_gen_edit_error(spec, "missing key 'nodes'");
        break;
    case E_MOBIUS: break;
    }
    return true;
}

/* Apply one edit to L (node indices of L as it is now). Returns an exit code. */
static int cs_gen_apply(cs_layout *L, const cs_gen_edit *e)
{
    cs_edit E;
    memset(&E, 0, sizeof E);
    double *value = NULL;
    cs_error err;
    cs_error_clear(&err);
    switch (e->kind) {
    case E_MOBIUS: {
        double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
        for (int64_t i = 0; i < L->nnodes; ++i)
            for (int c = 0; c < 2; ++c) lo[c] = fmin(lo[c], L->xy[2 * i + c]), hi[c] = fmax(hi[c], L->xy[2 * i + c]);
        E.kind = CS_EDIT_MOBIUS;
        E.mobius = cs_mobius_def_default();
        E.mobius.centre[0] = e->has_cx ? e->cx : 0.5 * (lo[0] + hi[0]);
        E.mobius.centre[1] = e->has_cy ? e->cy : 0.5 * (lo[1] + hi[1]);
        E.mobius.radius = e->has_radius ? e->radius : 0.5 * hypot(hi[0] - lo[0], hi[1] - lo[1]);
        E.mobius.height = e->height;
        E.mobius.rot_x = e->rx * CS_PI / 180, E.mobius.rot_y = e->ry * CS_PI / 180;
        break;
    }
    case E_HARMONIC:
        E.kind = CS_EDIT_HARMONIC, E.npoly = e->npoly, E.poly = e->poly, E.weights = e->weights;
        break;
    case E_BFF:
        E.kind = CS_EDIT_BFF;
        if (L->ntris == 0)
            return cs_gen_edit_error(e->spec, "needs a triangulated layout (the lattice families, before any topology edit)"),
                   CS_EXIT_USAGE;
        if (e->bff_mode == 0) {
            E.bff_target = CS_BFF_CURVATURE;
        } else {
            value = cs_calloc((size_t)L->nnodes, sizeof(double));
            int64_t *loop = cs_malloc(sizeof(int64_t) * (size_t)L->nnodes);
            if (!value || !loop) {
                cs_free(value), cs_free(loop);
                cs_cli_error("generate: out of memory");
                return CS_EXIT_INTERNAL;
            }
            if (e->bff_mode == 2) {
                E.bff_target = CS_BFF_SCALE;
                for (int64_t v = 0; v < L->nnodes; ++v)
                    value[v] = e->scale + e->gradient[0] * L->xy[2 * v] + e->gradient[1] * L->xy[2 * v + 1];
            } else {
                E.bff_target = CS_BFF_CURVATURE;
                int64_t nb = cs_mesh_boundary_loop(L->nnodes, L->ntris, L->tris, loop);
                for (int64_t i = 0; i < e->ncorners; ++i) {
                    int64_t c = e->corners[i];
                    bool on = false;
                    for (int64_t j = 0; j < nb && !on; ++j) on = loop[j] == c;
                    if (!on) {
                        cs_free(value), cs_free(loop);
                        cs_gen_edit_error(e->spec, "key 'corners': node %" PRId64 " is not on the boundary of the layout", c);
                        return CS_EXIT_USAGE;
                    }
                    value[c] = (e->angles ? e->angles[i] : 360.0 / (double)e->ncorners) * CS_PI / 180;
                }
            }
            cs_free(loop);
            E.bff_value = value;
        }
        break;
    case E_RBF: E.kind = CS_EDIT_RBF, E.nrbf = 1, E.rbf = &e->rbf; break;
    case E_DROP: E.kind = CS_EDIT_DROP_LONG, E.max_length = e->length; break;
    case E_REMOVE:
        for (int64_t i = 0; i < e->nremove; ++i)
            if (e->remove[i] >= L->nnodes) {
                cs_gen_edit_error(e->spec, "key 'nodes': node %" PRId64 " does not exist (nodes 0 to %" PRId64 ")", e->remove[i],
                                  L->nnodes - 1);
                return CS_EXIT_USAGE;
            }
        E.kind = CS_EDIT_REMOVE_NODES, E.nremove = e->nremove, E.remove = e->remove;
        break;
    }
    cs_status st = cs_layout_apply_edits(L, 1, &E, &err);
    cs_free(value);
    if (st == CS_OK) return CS_EXIT_OK;
    if (st == CS_ERR_INVALID || st == CS_ERR_NUMERIC) {
        cs_gen_edit_error(e->spec, "%s", err.message);
        return CS_EXIT_USAGE;
    }
    cs_cli_error("generate: %s: %s", e->spec, err.message);
    return cs_cli_exit_code(st);
}

/* ---------------------------------------------------------------------------------- */
/* Polar-rectangle edits of the annulus (--polar-edit): rbf:strength=S,extent=E[,theta=DEG,
 * rho=R] | profile:power=P | twist:angle=DEG (library: cs_layout_annulus_polar). */
static bool cs_gen_parse_polar(const char *spec, cs_polar_edit *e)
{
    static const char *const kinds[] = {"rbf", "profile", "twist"};
    static const char *const keys[][5] = {{"strength", "extent", "theta", "rho", NULL}, {"power", NULL}, {"angle", NULL}};
    static const char *const key_lists[] = {"strength, extent, theta, rho", "power", "angle"};
    memset(e, 0, sizeof *e);
    const char *colon = strchr(spec, ':');
    size_t klen = colon ? (size_t)(colon - spec) : strlen(spec);
    int kind = -1;
    for (int k = 0; k < 3; ++k)
        if (strlen(kinds[k]) == klen && !strncmp(spec, kinds[k], klen)) kind = k;
    if (kind < 0) {
        cs_cli_usage_error("generate", "option '--polar-edit' '%s': unknown edit '%.*s' (edits: rbf, profile, twist)", spec,
                           (int)klen, spec);
        return false;
    }
    e->kind = kind == 0 ? CS_POLAR_RBF : (kind == 1 ? CS_POLAR_PROFILE : CS_POLAR_TWIST);
    bool seen[4] = {false, false, false, false};
    for (const char *p = colon ? colon + 1 : ""; *p;) {
        const char *c = strchr(p, ','), *eq = strchr(p, '=');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (!eq || (size_t)(eq - p) >= len) {
            cs_cli_usage_error("generate", "option '--polar-edit' '%s': '%.*s' is not key=value (keys: %s)", spec, (int)len, p,
                               key_lists[kind]);
            return false;
        }
        size_t kl = (size_t)(eq - p);
        int ki = -1;
        for (int i = 0; keys[kind][i]; ++i)
            if (strlen(keys[kind][i]) == kl && !strncmp(p, keys[kind][i], kl)) ki = i;
        if (ki < 0) {
            cs_cli_usage_error("generate", "option '--polar-edit' '%s': unknown key '%.*s' for %s (keys: %s)", spec, (int)kl, p,
                               kinds[kind], key_lists[kind]);
            return false;
        }
        if (seen[ki]) {
            cs_cli_usage_error("generate", "option '--polar-edit' '%s': key '%s' given twice", spec, keys[kind][ki]);
            return false;
        }
        double v = 0;
        if (!cs_gen_strtod(eq + 1, len - kl - 1, &v)) {
            cs_cli_usage_error("generate", "option '--polar-edit' '%s': key '%s': '%.*s' is not a number", spec, keys[kind][ki],
                               (int)(len - kl - 1), eq + 1);
            return false;
        }
        seen[ki] = true;
        if (kind == 0) {
            if (ki == 0) e->strength = v;
            else if (ki == 1) e->extent = v;
            else if (ki == 2) e->theta = v * CS_PI / 180;
            else e->rho = v;
        } else if (kind == 1) {
            e->power = v;
        } else {
            e->tau = v * CS_PI / 180;
        }
        p = c ? c + 1 : p + len;
    }
    const char *missing = kind == 0 ? (!seen[0] ? "strength" : (!seen[1] ? "extent" : NULL)) : (!seen[0] ? keys[kind][0] : NULL);
    if (missing) {
        cs_cli_usage_error("generate", "option '--polar-edit' '%s': missing key '%s'", spec, missing);
        return false;
    }
    if ((kind == 0 && !(e->extent > 0)) || (kind == 1 && !(e->power > 0))) {
        cs_cli_usage_error("generate", "option '--polar-edit' '%s': key '%s' must be > 0", spec, kind == 0 ? "extent" : "power");
        return false;
    }
    return true;
}

/* ---------------------------------------------------------------------------------- */

typedef struct cs_gen_ring_ctx {
    double twist, power;
} cs_gen_ring_ctx;
static double cs_gen_ring_theta(double s, void *ctx)
{
    const cs_gen_ring_ctx *c = ctx;
    return c->twist * pow(s, c->power);
}

typedef struct cs_gen_args {
    int family;
    const char *family_name, *output, *name, *description;
    cs_lattice_def lat;
    bool has_origin;
    cs_annulus_def ann;
    cs_ring_def ring;
    cs_gen_ring_ctx ring_ctx;
    double r_inner, r_outer, rotation_deg;
    bool has_rin, has_rout;
    int k, edges, bins, dsteps;
    double young_gpa, poisson, density, width_mm, thickness_mm, dangle, ddelta;
    int nedits;
    cs_gen_edit edits[CS_GEN_MAX_EDITS];
    int npolar;
    cs_polar_edit polar[CS_GEN_MAX_EDITS];
    const char *compose_with;
    cs_compose_def compose;
    int used[O_COUNT];
} cs_gen_args;

static bool cs_gen_option(cs_gen_args *a, int k, const char *value)
{
    int iv = 0;
    double v[2];
    int nv = 0;
    switch (k) {
    case O_OUTPUT: a->output = value; return true;
    case O_NX: return cs_cli_int("generate", "nx", value, 2, 10000, &iv) && ((a->lat.nx = iv), true);
    case O_NY: return cs_cli_int("generate", "ny", value, 2, 10000, &iv) && ((a->lat.ny = iv), true);
    case O_DX: return cs_cli_positive("generate", "dx", value, &a->lat.dx);
    case O_DY: return cs_cli_positive("generate", "dy", value, &a->lat.dy);
    case O_ROTATION: return cs_gen_num("rotation", value, -INFINITY, INFINITY, false, &a->rotation_deg);
    case O_ORIGIN:
        if (!cs_gen_list(value, v, 2, &nv) || nv != 2) {
            cs_cli_usage_error("generate", "option '--origin': '%s' is not X,Y", value);
            return false;
        }
        a->lat.origin[0] = v[0], a->lat.origin[1] = v[1], a->has_origin = true;
        return true;
    case O_NANGULAR: return cs_cli_int("generate", "nangular", value, 3, 100000, &iv) && ((a->ann.nangular = iv), true);
    case O_NRINGS: return cs_cli_int("generate", "nrings", value, 2, 100000, &iv) && ((a->ann.nrings = iv), true);
    case O_RIN: a->has_rin = true; return cs_gen_num("r-inner", value, 0, INFINITY, false, &a->r_inner);
    case O_ROUT: a->has_rout = true; return cs_cli_positive("generate", "r-outer", value, &a->r_outer);
    case O_RHOMBIC: a->ann.rhombic = true; return true;
    case O_SEAM: {
        double s = 0;
        if (!cs_gen_num("seam-stub", value, 0, 0.5, false, &s)) return false;
        if (s >= 0.5) {
            cs_cli_usage_error("generate", "option '--seam-stub': %s is outside [0, 0.5)", value);
            return false;
        }
        a->ann.seam_stub = s;
        return true;
    }
    case O_COPIES: return cs_cli_int("generate", "copies", value, 2, 100000, &iv) && ((a->ring.ncopies = iv), true);
    case O_TWIST: {
        double t = 0;
        if (!cs_cli_positive("generate", "twist", value, &t)) return false;
        a->ring_ctx.twist = t * CS_PI / 180;
        return true;
    }
    case O_POWER: return cs_cli_positive("generate", "power", value, &a->ring_ctx.power);
    case O_K: return cs_cli_int("generate", "control-points", value, 0, 100, &a->k);
    case O_EDGES: return cs_cli_int("generate", "edges-per-segment", value, 5, 10000, &a->edges);
    case O_YOUNG: return cs_cli_positive("generate", "young", value, &a->young_gpa);
    case O_POISSON: {
        if (!cs_gen_num("poisson", value, -1, 0.5, true, &a->poisson)) return false;
        return true;
    }
    case O_DENSITY: return cs_cli_positive("generate", "density", value, &a->density);
    case O_WIDTH: return cs_cli_positive("generate", "width", value, &a->width_mm);
    case O_THICKNESS: return cs_cli_positive("generate", "thickness", value, &a->thickness_mm);
    case O_NAME: a->name = value; return true;
    case O_DESCRIPTION: a->description = value; return true;
    case O_DANGLE: return cs_gen_num("deploy-angle", value, 0, 180, true, &a->dangle);
    case O_DDELTA: return cs_gen_num("deploy-delta", value, -180, 180, true, &a->ddelta);
    case O_DSTEPS: return cs_cli_int("generate", "deploy-steps", value, 1, 100000, &a->dsteps);
    case O_BINS: return cs_cli_int("generate", "bins", value, 1, 360, &a->bins);
    case O_EDIT:
        if (a->nedits >= CS_GEN_MAX_EDITS) {
            cs_cli_usage_error("generate", "option '--edit': at most %d edits", CS_GEN_MAX_EDITS);
            return false;
        }
        if (!cs_gen_parse_edit(value, &a->edits[a->nedits])) {
            cs_gen_edit_free(&a->edits[a->nedits]);
            return false;
        }
        ++a->nedits;
        return true;
    case O_COMPOSE: a->compose_with = value; return true;
    case O_CUT: {
        double c[4];
        int nc = 0;
        if (!cs_gen_list(value, c, 4, &nc) || nc != 4 || !(hypot(c[2], c[3]) > 0)) {
            cs_cli_usage_error("generate", "option '--cut': '%s' is not X,Y,DX,DY with a nonzero direction", value);
            return false;
        }
        a->compose.point[0] = c[0], a->compose.point[1] = c[1], a->compose.direction[0] = c[2], a->compose.direction[1] = c[3];
        return true;
    }
    case O_CUTTOL: return cs_cli_positive("generate", "cut-tol", value, &a->compose.tol);
    case O_POLAR:
        if (a->npolar >= CS_GEN_MAX_EDITS) {
            cs_cli_usage_error("generate", "option '--polar-edit': at most %d edits", CS_GEN_MAX_EDITS);
            return false;
        }
        if (!cs_gen_parse_polar(value, &a->polar[a->npolar])) return false;
        ++a->npolar;
        return true;
    }
    return false;
}

/* The default description: "cshell generate" and the arguments, without the output. */
static char *cs_gen_command_line(int argc, char **argv)
{
    size_t n = 32;
    for (int i = 0; i < argc; ++i) n += strlen(argv[i]) + 3;
    char *s = cs_malloc(n);
    if (!s) return NULL;
    strcpy(s, "cshell generate");
    for (int i = 1; i < argc; ++i) {
        const char *x = argv[i];
        if (!strcmp(x, "-o") || !strcmp(x, "--output")) {
            ++i;
            continue;
        }
        if (!strncmp(x, "--output=", 9)) continue;
        strcat(s, " "), strcat(s, x);
    }
    return s;
}

/* Build the family's layout. */
static int cs_gen_layout(cs_gen_args *a, cs_layout *L)
{
    cs_error err;
    cs_error_clear(&err);
    cs_status st = CS_OK;
    if (a->family & F_GRID) {
        cs_lattice_def d = a->lat;
        d.rhombic = a->family == F_RHO;
        d.rotation = a->rotation_deg * CS_PI / 180;
        d.control_points = a->k;
        if (!a->has_origin) { /* grid centre on 0 */
            double cx = 0.5 * (double)(d.nx - 1) * d.dx, cy = 0.5 * (double)(d.ny - 1) * d.dy;
            double c = cos(d.rotation), s = sin(d.rotation);
            d.origin[0] = -(c * cx - s * cy), d.origin[1] = -(s * cx + c * cy);
        }
        st = cs_layout_lattice(&d, L, &err);
    } else if (a->family == F_ANN) {
        cs_annulus_def d = a->ann;
        d.r_inner = a->has_rin ? a->r_inner : 0.15, d.r_outer = a->has_rout ? a->r_outer : 0.3;
        d.control_points = a->k;
        if (d.rhombic && d.nangular % 2)
            return cs_cli_usage_error("generate", "option '--nangular': %" PRId64 " must be even with '--rhombic'", d.nangular);
        if (!(d.r_inner > 0))
            return cs_cli_usage_error("generate", "option '--r-inner': %g must be > 0 for an annulus", d.r_inner);
        if (!(d.r_outer > d.r_inner))
            return cs_cli_usage_error("generate", "option '--r-outer': %g must be above the inner radius %g", d.r_outer,
                                      d.r_inner);
        st = a->npolar ? cs_layout_annulus_polar(&d, a->npolar, a->polar, L, &err) : cs_layout_annulus(&d, L, &err);
    } else {
        cs_ring_def d = a->ring;
        d.r_inner = a->has_rin ? a->r_inner : 0.1, d.r_outer = a->has_rout ? a->r_outer : 0.3;
        d.control_points = a->k;
        d.theta = cs_gen_ring_theta, d.ctx = &a->ring_ctx;
        if (!(d.r_outer > d.r_inner))
            return cs_cli_usage_error("generate", "option '--r-outer': %g must be above the inner radius %g", d.r_outer,
                                      d.r_inner);
        if (a->ring_ctx.twist * (double)d.ncopies < CS_PI * (1 - 1e-12))
            return cs_cli_usage_error("generate", "option '--twist': %g deg is too small for %" PRId64
                                      " copies (needs at least 180/copies = %g deg)", a->ring_ctx.twist * 180 / CS_PI,
                                      d.ncopies, 180.0 / (double)d.ncopies);
        st = cs_layout_ring(&d, L, &err);
    }
    if (st == CS_OK) return CS_EXIT_OK;
    if (st == CS_ERR_INVALID) return cs_cli_usage_error("generate", "%s: %s", a->family_name, err.message);
    cs_cli_error("generate: %s", err.message);
    return cs_cli_exit_code(st);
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
    cs_design *d = cs_design_file_design(f);
    int64_t nc = cs_design_ncurves(d);
    int *fam = cs_malloc(sizeof(int) * (size_t)(nc + 1));
    cs_layout B, C;
    memset(&B, 0, sizeof B), memset(&C, 0, sizeof C);
    cs_status st = fam ? CS_OK : cs_error_set(&err, CS_ERR_NOMEM, "generate: out of memory");
    for (int64_t c = 0; c < nc && st == CS_OK; ++c) fam[c] = cs_design_file_family(f, c);
    if (st == CS_OK) st = cs_layout_from_design(d, cs_design_file_q(f), fam, &B, &err);
    if (st == CS_OK) st = cs_layout_compose(L, &B, &a->compose, &C, &err);
    cs_free(fam);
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
        /* bins of the angles in degrees, with a 0.001 deg tolerance: a right angle computed as
         * 89.9999 (the sampled tangents, the solves of the maps) counts as 90 */
        memset(s.hist, 0, sizeof(int64_t) * (size_t)s.nbins);
        for (int64_t j = 0; j < s.njoints; ++j) {
            int64_t bin = (int64_t)floor((s.angles[j] * deg + 1e-3) / (180.0 / (double)s.nbins));
            s.hist[bin < 0 ? 0 : (bin >= s.nbins ? s.nbins - 1 : bin)]++;
        }
        int64_t lo = 0, hi = s.nbins - 1, top = 1;
        while (lo < hi && s.hist[lo] == 0) ++lo;
        while (hi > lo && s.hist[hi] == 0) --hi;
        for (int64_t b = 0; b < s.nbins; ++b) top = s.hist[b] > top ? s.hist[b] : top;
        for (int64_t b = lo; b <= hi; ++b) {
            double w = 180.0 / (double)s.nbins;
            int bar = (int)((40 * s.hist[b] + top - 1) / top);
            fprintf(stderr, "generate:   [%6.1f, %6.1f) deg %6" PRId64 " %.*s\n", (double)b * w, (double)(b + 1) * w,
                    s.hist[b], bar, "########################################");
        }
    }
    cs_angle_stats_free(&s);
    return CS_EXIT_OK;
}

int cs_cmd_generate(int argc, char **argv)
{
    cs_gen_args *a = cs_calloc(1, sizeof *a);
    if (!a) {
        cs_cli_error("generate: out of memory");
        return CS_EXIT_INTERNAL;
    }
    a->lat = cs_lattice_def_default();
    a->lat.dx = a->lat.dy = 0.1;
    a->ann = cs_annulus_def_default();
    a->ring = cs_ring_def_default();
    a->ring_ctx = (cs_gen_ring_ctx){CS_PI / 2, 1};
    a->k = 1, a->edges = 8, a->bins = 18;
    a->young_gpa = 26, a->poisson = 0.28, a->density = 1900, a->width_mm = 10, a->thickness_mm = 1.5;
    a->dangle = NAN, a->ddelta = NAN;
    a->compose = cs_compose_def_default();

    int code = CS_EXIT_OK;
    cs_cli_args it;
    cs_cli_args_init(&it, "generate", argc, argv);
    const char *value = NULL;
    int k;
    while (code == CS_EXIT_OK && (k = cs_cli_next(&it, cs_gen_options, &value)) != CS_CLI_END) {
        if (k == CS_CLI_BAD) code = CS_EXIT_USAGE;
        else if (k == O_HELP) {
            fputs(cs_generate_help, stdout);
            code = -1;
        } else if (k == CS_CLI_POSITIONAL) {
            if (a->family_name) code = cs_cli_usage_error("generate", "unexpected argument '%s'", value);
            else {
                a->family_name = value;
                for (size_t f = 0; f < sizeof cs_gen_families / sizeof cs_gen_families[0]; ++f)
                    if (!strcmp(value, cs_gen_families[f].name)) a->family = cs_gen_families[f].flag;
                if (!a->family)
                    code = cs_cli_usage_error("generate", "unknown family '%s' (families: lattice, rhombic, annulus, ring)",
                                              value);
            }
        } else {
            if (a->used[k] && k != O_EDIT && k != O_POLAR)
                code = cs_cli_usage_error("generate", "option '--%s' given twice", cs_gen_options[k].name);
            else if (!cs_gen_option(a, k, value)) code = CS_EXIT_USAGE;
            a->used[k]++;
        }
    }
    if (code == CS_EXIT_OK && !a->family_name)
        code = cs_cli_usage_error("generate", "missing the family (lattice, rhombic, annulus or ring)");
    for (int o = 0; code == CS_EXIT_OK && o < O_COUNT; ++o)
        if (a->used[o] && !(cs_gen_option_families[o] & a->family))
            code = cs_cli_usage_error("generate", "option '--%s' does not apply to family '%s'", cs_gen_options[o].name,
                                      a->family_name);
    if (code == CS_EXIT_OK && !a->output) code = cs_cli_usage_error("generate", "missing the design file (-o DESIGN.json)");
    if (code == CS_EXIT_OK && a->used[O_DANGLE] && a->used[O_DDELTA])
        code = cs_cli_usage_error("generate", "give at most one of '--deploy-angle' and '--deploy-delta'");

    if (code == CS_EXIT_OK && a->compose_with && !a->used[O_CUT])
        code = cs_cli_usage_error("generate", "option '--compose-with' needs '--cut X,Y,DX,DY'");
    if (code == CS_EXIT_OK && !a->compose_with && (a->used[O_CUT] || a->used[O_CUTTOL]))
        code = cs_cli_usage_error("generate", "options '--cut' and '--cut-tol' need '--compose-with'");
    cs_layout L;
    memset(&L, 0, sizeof L);
    if (code == CS_EXIT_OK) code = cs_gen_layout(a, &L);
    for (int e = 0; code == CS_EXIT_OK && e < a->nedits; ++e) code = cs_gen_apply(&L, &a->edits[e]);
    if (code == CS_EXIT_OK && a->compose_with) code = cs_gen_compose(a, &L);
    char *desc = NULL, *text = NULL;
    cs_error err;
    cs_error_clear(&err);
    if (code == CS_EXIT_OK) {
        /* the text, read back by the design reader before anything is printed or written */
        desc = a->description ? NULL : cs_gen_command_line(argc, argv);
        cs_design_write_def w = cs_design_write_def_default();
        w.name = a->name ? a->name : a->family_name;
        w.description = a->description ? a->description : desc;
        w.E = a->young_gpa * 1e9, w.nu = a->poisson, w.density = a->density;
        w.width = a->width_mm * 1e-3, w.height = a->thickness_mm * 1e-3;
        w.control_points = L.control_points, w.edges_per_segment = a->edges;
        w.nnodes = L.nnodes, w.xy = L.xy, w.ncurves = L.ncurves, w.curves = L.curves;
        w.offsets = L.control_points > 0 ? L.offsets : NULL;
        w.deploy_angle_deg = a->dangle, w.deploy_delta_deg = a->ddelta, w.deploy_steps = a->dsteps;
        text = cs_design_file_format_text(&w, &err);
        cs_design_file *f = text ? cs_design_file_parse(text, a->output, &err) : NULL;
        if (!f) {
            if (err.status == CS_ERR_INVALID || err.status == CS_ERR_PARSE)
                code = cs_cli_usage_error("generate", "the generated design does not load: %s", err.message);
            else {
                cs_cli_error("generate: %s", err.message);
                code = cs_cli_exit_code(err.status);
            }
        }
        cs_design_file_destroy(&f);
    }
    if (code == CS_EXIT_OK) code = cs_gen_angles(a, &L);
    if (code == CS_EXIT_OK) {
        cs_status st = cs_write_file_atomic(a->output, text, strlen(text), &err);
        if (st != CS_OK) {
            cs_cli_error("%s", err.message);
            code = cs_cli_exit_code(st);
        } else {
            int64_t free_ends = L.nnodes;
            int64_t *cnt = cs_calloc((size_t)L.nnodes + 1, sizeof(int64_t));
            if (cnt) {
                for (int64_t i = 0; i < L.curve_start[L.ncurves]; ++i) ++cnt[L.curve_nodes[i]];
                free_ends = 0;
                for (int64_t i = 0; i < L.nnodes; ++i) free_ends += cnt[i] == 1;
                cs_free(cnt);
            }
            fprintf(stderr, "generate: %s: %" PRId64 " nodes (%" PRId64 " joints, %" PRId64 " free ends), %" PRId64
                    " curves, %" PRId64 " segments, k = %" PRId64 " -> %s\n", a->family_name, L.nnodes,
                    L.nnodes - free_ends, free_ends, L.ncurves, cs_layout_nsegments(&L), L.control_points, a->output);
        }
    }
    cs_free(text);
    cs_free(desc);
    cs_layout_free(&L);
    for (int e = 0; e < a->nedits; ++e) cs_gen_edit_free(&a->edits[e]);
    cs_free(a);
    return code < 0 ? CS_EXIT_OK : code;
}
