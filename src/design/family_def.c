/* Topology families by name with their options as text (include/cshell/design_family_def.h):
 * one table of options drives setting from text, checking and the "does not apply" rules;
 * cs_family_layout builds the family's layout with the builders of family.c and compose.c. */
#include "cshell/design_family_def.h"

#include <inttypes.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "cshell/design_edit.h"

enum { MAX_POLAR = 64 };

static const char *const family_names[] = {"lattice", "rhombic", "annulus", "ring"};
enum { NFAMILIES = 4 };

#define K_GRID ((1u << CS_FAMILY_LATTICE) | (1u << CS_FAMILY_RHOMBIC))
#define K_ANN (1u << CS_FAMILY_ANNULUS)
#define K_RING (1u << CS_FAMILY_RING)
#define K_ALL (K_GRID | K_ANN | K_RING)

typedef enum opt_type {
    O_INT,      /* int64_t in [lo, hi] */
    O_POSITIVE, /* double > 0 */
    O_RANGE,    /* double in the interval lo, hi (open ends where marked) */
    O_POINT,    /* X,Y (the origin) */
    O_FLAG,     /* bool, no value */
    O_POLAR     /* one more polar-rectangle edit */
} opt_type;

typedef struct opt_def {
    const char *name;
    unsigned kinds;
    opt_type type;
    size_t off;
    double lo, hi;
    bool lo_open, hi_open;
} opt_def;

#define OFF(f) offsetof(cs_family_def, f)
static const opt_def options[] = {
    {"nx", K_GRID, O_INT, OFF(nx), 2, 10000, false, false},
    {"ny", K_GRID, O_INT, OFF(ny), 2, 10000, false, false},
    {"dx", K_GRID, O_POSITIVE, OFF(dx), 0, 0, false, false},
    {"dy", K_GRID, O_POSITIVE, OFF(dy), 0, 0, false, false},
    {"rotation", K_GRID, O_RANGE, OFF(rotation), -INFINITY, INFINITY, false, false},
    {"origin", K_GRID, O_POINT, OFF(origin), 0, 0, false, false},
    {"nangular", K_ANN, O_INT, OFF(nangular), 3, 100000, false, false},
    {"nrings", K_ANN, O_INT, OFF(nrings), 2, 100000, false, false},
    {"r-inner", K_ANN | K_RING, O_RANGE, OFF(r_inner), 0, INFINITY, false, false},
    {"r-outer", K_ANN | K_RING, O_POSITIVE, OFF(r_outer), 0, 0, false, false},
    {"rhombic", K_ANN, O_FLAG, OFF(rhombic), 0, 0, false, false},
    {"seam-stub", K_ANN, O_RANGE, OFF(seam_stub), 0, 0.5, false, true},
    {"closed", K_ANN, O_FLAG, OFF(closed), 0, 0, false, false},
    {"seam", K_ANN, O_FLAG, OFF(seam), 0, 0, false, false},
    {"copies", K_RING, O_INT, OFF(ncopies), 2, 100000, false, false},
    {"twist", K_RING, O_POSITIVE, OFF(twist), 0, 0, false, false},
    {"power", K_RING, O_POSITIVE, OFF(power), 0, 0, false, false},
    {"control-points", K_ALL, O_INT, OFF(control_points), 0, 100, false, false},
    {"polar-edit", K_ANN, O_POLAR, 0, 0, 0, false, false},
};
#undef OFF
enum { NOPTIONS = sizeof options / sizeof options[0] };

bool cs_family_annulus_closed(const cs_family_def *def)
{
    return !def->rhombic && !def->seam; /* closed by default; '--closed' only insists */
}

cs_family_def cs_family_def_default(cs_family_kind kind)
{
    cs_family_def d;
    memset(&d, 0, sizeof d);
    d.kind = kind;
    d.nx = d.ny = 6, d.dx = d.dy = 0.1;
    d.nangular = 12, d.nrings = 4, d.seam_stub = 0.25;
    d.ncopies = 8, d.twist = 90, d.power = 1;
    d.r_inner = d.r_outer = NAN;
    d.control_points = 1;
    return d;
}

void cs_family_def_free(cs_family_def *def)
{
    if (!def) return;
    cs_free(def->polar);
    memset(def, 0, sizeof *def);
}

const char *cs_family_kind_name(cs_family_kind kind)
{
    return (unsigned)kind < NFAMILIES ? family_names[kind] : "unknown";
}

cs_status cs_family_kind_parse(const char *name, cs_family_kind *out, cs_error *err)
{
    for (int f = 0; name && f < NFAMILIES; ++f)
        if (!strcmp(name, family_names[f])) {
            *out = (cs_family_kind)f;
            return CS_OK;
        }
    return cs_error_set(err, CS_ERR_INVALID, "unknown family '%s' (families: lattice, rhombic, annulus, ring)",
                        name ? name : "");
}

static const opt_def *find_option(const char *name)
{
    for (int i = 0; name && i < NOPTIONS; ++i)
        if (!strcmp(name, options[i].name)) return options + i;
    return NULL;
}

unsigned cs_family_option_kinds(const char *name)
{
    const opt_def *o = find_option(name);
    return o ? o->kinds : 0;
}

bool cs_family_option_is_flag(const char *name)
{
    const opt_def *o = find_option(name);
    return o && o->type == O_FLAG;
}

/* ---------------------------------------------------------------------------------- */
/* Setting from text */

static cs_status set_range(const opt_def *o, const char *value, double *out, cs_error *err)
{
    double v = 0;
    if (!cs_parse_double(value, strlen(value), &v))
        return cs_error_set(err, CS_ERR_INVALID, "option '--%s': '%s' is not a number", o->name, value);
    bool above = o->lo_open ? v > o->lo : v >= o->lo, below = o->hi_open ? v < o->hi : v <= o->hi;
    if (above && below) {
        *out = v;
        return CS_OK;
    }
    if (isinf(o->hi))
        return cs_error_set(err, CS_ERR_INVALID, "option '--%s': %s must be %s %g", o->name, value, o->lo_open ? ">" : ">=",
                            o->lo);
    return cs_error_set(err, CS_ERR_INVALID, "option '--%s': %s is outside %s%g, %g%s", o->name, value,
                        o->lo_open ? "(" : "[", o->lo, o->hi, o->hi_open ? ")" : "]");
}

static cs_status add_polar(cs_family_def *def, const char *value, cs_error *err)
{
    if (def->npolar >= MAX_POLAR)
        return cs_error_set(err, CS_ERR_INVALID, "option '--polar-edit': at most %d edits", MAX_POLAR);
    cs_polar_edit e;
    cs_status st = cs_polar_edit_parse(value, &e, err);
    if (st != CS_OK) {
        char msg[CS_ERROR_MSG_LEN];
        snprintf(msg, sizeof msg, "%s", err->message);
        return cs_error_set(err, st, "option '--polar-edit' '%s': %s", value, msg);
    }
    cs_polar_edit *p = cs_realloc(def->polar, sizeof *p * (size_t)(def->npolar + 1));
    if (!p) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    def->polar = p;
    def->polar[def->npolar++] = e;
    return CS_OK;
}

static cs_status set_value(cs_family_def *def, const opt_def *o, const char *value, cs_error *err)
{
    void *field = (char *)def + o->off;
    double *d = field;
    switch (o->type) {
    case O_INT:
        if (!cs_parse_int64(value, strlen(value), (int64_t)o->lo, (int64_t)o->hi, field))
            return cs_error_set(err, CS_ERR_INVALID, "option '--%s': '%s' is not an integer in [%" PRId64 ", %" PRId64 "]",
                                o->name, value, (int64_t)o->lo, (int64_t)o->hi);
        return CS_OK;
    case O_POSITIVE:
        if (!cs_parse_double(value, strlen(value), d) || !(*d > 0))
            return cs_error_set(err, CS_ERR_INVALID, "option '--%s': '%s' is not a positive number", o->name, value);
        return CS_OK;
    case O_RANGE:
        if (o->off == offsetof(cs_family_def, seam_stub)) def->seam = true; /* stubs exist at a seam only */
        return set_range(o, value, d, err);
    case O_POINT: {
        int64_t n = 0;
        double v[2];
        if (!cs_parse_double_list(value, v, 2, &n) || n != 2)
            return cs_error_set(err, CS_ERR_INVALID, "option '--%s': '%s' is not X,Y", o->name, value);
        d[0] = v[0], d[1] = v[1], def->has_origin = true;
        return CS_OK;
    }
    case O_FLAG: *(bool *)field = true; return CS_OK;
    case O_POLAR: return add_polar(def, value, err);
    }
    return CS_OK;
}

cs_status cs_family_def_set(cs_family_def *def, const char *name, const char *value, cs_error *err)
{
    cs_error local;
    if (!err) err = &local;
    const opt_def *o = find_option(name);
    if (!def || !o) return cs_error_set(err, CS_ERR_INVALID, "unknown family option '%s'", name ? name : "");
    if ((o->type == O_FLAG) != (value == NULL))
        return cs_error_set(err, CS_ERR_INVALID, "option '--%s' %s", o->name, value ? "takes no value" : "needs a value");
    return set_value(def, o, value, err);
}

/* ---------------------------------------------------------------------------------- */
/* Checking a definition */

/* Option o of def through its text form (the messages of cs_family_def_set). */
static cs_status check_option(const cs_family_def *def, const opt_def *o, cs_error *err)
{
    char text[64];
    const void *field = (const char *)def + o->off;
    const double *d = field;
    bool radius = o->off == offsetof(cs_family_def, r_inner) || o->off == offsetof(cs_family_def, r_outer);
    if (radius && isnan(*d)) return CS_OK; /* the family's default radius */
    if (o->type == O_INT) snprintf(text, sizeof text, "%" PRId64, *(const int64_t *)field);
    else if (o->type == O_POSITIVE || o->type == O_RANGE) snprintf(text, sizeof text, "%.17g", *d);
    else if (o->type == O_POINT && def->has_origin) snprintf(text, sizeof text, "%.17g,%.17g", d[0], d[1]);
    else return CS_OK;
    cs_family_def scratch = *def;
    return set_value(&scratch, o, text, err);
}

/* The radii with the family's defaults for NaN. */
static void radii(const cs_family_def *def, double *r_inner, double *r_outer)
{
    *r_inner = !isnan(def->r_inner) ? def->r_inner : (def->kind == CS_FAMILY_RING ? 0.1 : 0.15);
    *r_outer = !isnan(def->r_outer) ? def->r_outer : 0.3;
}

static cs_status check_annulus(const cs_family_def *def, cs_error *err)
{
    double ri, ro;
    radii(def, &ri, &ro);
    if (def->rhombic && def->nangular % 2)
        return cs_error_set(err, CS_ERR_INVALID, "option '--nangular': %" PRId64 " must be even with '--rhombic'", def->nangular);
    if (def->closed && def->seam)
        return cs_error_set(err, CS_ERR_INVALID, "options '--closed' and '--seam' (or '--seam-stub') exclude each other");
    if (def->closed && def->rhombic)
        return cs_error_set(err, CS_ERR_INVALID, "option '--closed': the rhombic annulus has spirals, not rings");
    if (!(ri > 0)) return cs_error_set(err, CS_ERR_INVALID, "option '--r-inner': %g must be > 0 for an annulus", ri);
    if (!(ro > ri)) return cs_error_set(err, CS_ERR_INVALID, "option '--r-outer': %g must be above the inner radius %g", ro, ri);
    return CS_OK;
}

/* The copies of the ring cross where θ(s) - θ(0) = π m / n, m >= 1: the curve must turn by at
 * least π / n (cs_ring_def). */
static cs_status check_ring(const cs_family_def *def, cs_error *err)
{
    double ri, ro;
    radii(def, &ri, &ro);
    if (!(ro > ri)) return cs_error_set(err, CS_ERR_INVALID, "option '--r-outer': %g must be above the inner radius %g", ro, ri);
    double twist = def->twist * CS_PI / 180;
    if (twist * (double)def->ncopies < CS_PI * (1 - 1e-12))
        return cs_error_set(err, CS_ERR_INVALID,
                            "option '--twist': %g deg is too small for %" PRId64 " copies (needs at least 180/copies = %g deg)",
                            twist * 180 / CS_PI, def->ncopies, 180.0 / (double)def->ncopies);
    return CS_OK;
}

cs_status cs_family_def_check(const cs_family_def *def, cs_error *err)
{
    if (!def) return cs_error_set(err, CS_ERR_INVALID, "family: NULL argument");
    if ((unsigned)def->kind >= NFAMILIES) return cs_error_set(err, CS_ERR_INVALID, "family: unknown kind %d", (int)def->kind);
    cs_error local;
    if (!err) err = &local;
    for (int i = 0; i < NOPTIONS; ++i)
        if ((options[i].kinds >> def->kind) & 1) {
            cs_status st = check_option(def, options + i, err);
            if (st != CS_OK) return st;
        }
    if (def->kind == CS_FAMILY_ANNULUS) return check_annulus(def, err);
    if (def->kind == CS_FAMILY_RING) return check_ring(def, err);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Layouts */

static cs_status lattice_layout(const cs_family_def *def, cs_layout *out, cs_error *err)
{
    cs_lattice_def d = cs_lattice_def_default();
    d.nx = def->nx, d.ny = def->ny, d.dx = def->dx, d.dy = def->dy;
    d.rhombic = def->kind == CS_FAMILY_RHOMBIC;
    d.rotation = def->rotation * CS_PI / 180;
    d.control_points = def->control_points;
    if (def->has_origin) {
        d.origin[0] = def->origin[0], d.origin[1] = def->origin[1];
    } else { /* grid centre on 0 */
        double cx = 0.5 * (double)(d.nx - 1) * d.dx, cy = 0.5 * (double)(d.ny - 1) * d.dy;
        double c = cos(d.rotation), s = sin(d.rotation);
        d.origin[0] = -(c * cx - s * cy), d.origin[1] = -(s * cx + c * cy);
    }
    return cs_layout_lattice(&d, out, err);
}

static cs_status annulus_layout(const cs_family_def *def, cs_layout *out, cs_error *err)
{
    cs_annulus_def d = cs_annulus_def_default();
    d.nangular = def->nangular, d.nrings = def->nrings, d.rhombic = def->rhombic, d.seam_stub = def->seam_stub;
    d.closed = cs_family_annulus_closed(def);
    radii(def, &d.r_inner, &d.r_outer);
    d.control_points = def->control_points;
    return def->npolar ? cs_layout_annulus_polar(&d, def->npolar, def->polar, out, err) : cs_layout_annulus(&d, out, err);
}

typedef struct ring_curve {
    double twist, power; /* rad, 1 */
} ring_curve;
static double ring_theta(double s, void *ctx)
{
    const ring_curve *c = ctx;
    return c->twist * pow(s, c->power);
}

static cs_status ring_layout(const cs_family_def *def, cs_layout *out, cs_error *err)
{
    cs_ring_def d = cs_ring_def_default();
    ring_curve curve = {def->twist * CS_PI / 180, def->power};
    d.ncopies = def->ncopies;
    radii(def, &d.r_inner, &d.r_outer);
    d.control_points = def->control_points;
    d.theta = ring_theta, d.ctx = &curve;
    return cs_layout_ring(&d, out, err);
}

cs_status cs_family_layout(const cs_family_def *def, cs_layout *out, cs_error *err)
{
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "family: NULL argument");
    memset(out, 0, sizeof *out);
    cs_error local;
    if (!err) err = &local;
    cs_status st = cs_family_def_check(def, err);
    if (st != CS_OK) return st;
    if (def->kind == CS_FAMILY_ANNULUS) st = annulus_layout(def, out, err);
    else if (def->kind == CS_FAMILY_RING) st = ring_layout(def, out, err);
    else st = lattice_layout(def, out, err);
    if (st != CS_OK) {
        char msg[CS_ERROR_MSG_LEN];
        snprintf(msg, sizeof msg, "%s", err->message);
        cs_error_set(err, st, "%s: %s", cs_family_kind_name(def->kind), msg);
    }
    return st;
}
