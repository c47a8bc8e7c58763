/* The text form of edits (include/cshell/design_edit.h): parsing, checking and formatting,
 * driven by one table of keys per kind, and the text form of the polar-rectangle edits. */
#include "cshell/design_edit.h"

#include <inttypes.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "design/spec_text.h"

/* How a key's value is written and stored. */
typedef enum value_type {
    V_NUM,     /* one number (double at off) */
    V_PAIR,    /* X,Y (double[2] at off) */
    V_POLYGON, /* x1,y1;x2,y2;... (count at off, array at arr) */
    V_WEIGHTS, /* cotan | meanvalue (cs_harmonic_weights at off) */
    V_SHAPE,   /* disk (nothing stored: the default mode) */
    V_INDICES, /* i,j,... node indices >= 0 (count at off, array at arr) */
    V_ANGLES   /* a1,a2,... numbers (count at off, array at arr) */
} value_type;

typedef struct key_def {
    const char *name;
    value_type type;
    size_t off, arr;
    bool positive;   /* V_NUM: > 0 */
    bool required;   /* "missing key" when absent */
    int mode;        /* BFF: the mode the key belongs to (-1: every mode) */
    bool sets_mode;  /* BFF: giving the key selects its mode */
    int64_t min_count; /* V_INDICES: at least this many */
    const char *what;  /* V_PAIR: how the pair is written, for messages */
} key_def;

#define OFF(f) offsetof(cs_edit, f)
#define NUM(n, f) {n, V_NUM, OFF(f), 0, false, false, -1, false, 0, NULL}
#define POS(n, f, req) {n, V_NUM, OFF(f), 0, true, req, -1, false, 0, NULL}
static const key_def mobius_keys[] = {
    NUM("height", mobius.height), NUM("rx", mobius.rx), NUM("ry", mobius.ry),
    POS("radius", mobius.radius, false), NUM("cx", mobius.cx), NUM("cy", mobius.cy), {NULL}};
static const key_def harmonic_keys[] = {
    {"polygon", V_POLYGON, OFF(harmonic.npoly), OFF(harmonic.poly), false, true, -1, false, 0, NULL},
    {"weights", V_WEIGHTS, OFF(harmonic.weights), 0, false, false, -1, false, 0, NULL}, {NULL}};
static const key_def bff_keys[] = {
    {"shape", V_SHAPE, 0, 0, false, false, CS_EDIT_BFF_DISK, true, 0, NULL},
    {"corners", V_INDICES, OFF(bff.ncorners), OFF(bff.corners), false, false, CS_EDIT_BFF_CORNERS, true, 3, NULL},
    {"angles", V_ANGLES, OFF(bff.nangles), OFF(bff.angles), false, false, CS_EDIT_BFF_CORNERS, false, 0, NULL},
    {"scale", V_NUM, OFF(bff.scale), 0, false, false, CS_EDIT_BFF_SCALE, true, 0, NULL},
    {"gradient", V_PAIR, OFF(bff.gradient), 0, false, false, CS_EDIT_BFF_SCALE, false, 0, "GX,GY"}, {NULL}};
static const key_def rbf_keys[] = {
    {"strength", V_NUM, OFF(rbf.strength), 0, false, true, -1, false, 0, NULL},
    POS("extent", rbf.extent, true), NUM("x", rbf.centre[0]), NUM("y", rbf.centre[1]), {NULL}};
static const key_def drop_keys[] = {POS("length", drop_length, true), {NULL}};
static const key_def remove_keys[] = {
    {"nodes", V_INDICES, OFF(remove.nnodes), OFF(remove.nodes), false, true, -1, false, 1, NULL}, {NULL}};
#undef NUM
#undef POS
#undef OFF

static const key_def *const kind_keys[] = {
    [CS_EDIT_MOBIUS] = mobius_keys, [CS_EDIT_HARMONIC] = harmonic_keys, [CS_EDIT_BFF] = bff_keys,
    [CS_EDIT_RBF] = rbf_keys,       [CS_EDIT_DROP_LONG] = drop_keys,    [CS_EDIT_REMOVE_NODES] = remove_keys,
};
enum { NKINDS = 6, MAX_KEYS = 8 };

#define AT(e, k, T) ((T *)((char *)(e) + (k)->off))
#define ARRAY(e, k, T) ((T **)((char *)(e) + (k)->arr))

/* The key names of a kind (NULL-terminated) into names (MAX_KEYS entries). */
static void key_names(const key_def *keys, const char **names)
{
    int i = 0;
    for (; keys[i].name; ++i) names[i] = keys[i].name;
    names[i] = NULL;
}

/* Whether key k takes part in e (BFF keys only in their mode). */
static bool key_active(const cs_edit *e, const key_def *k)
{
    return k->mode < 0 || (e->kind == CS_EDIT_BFF && (int)e->bff.mode == k->mode);
}

/* ---------------------------------------------------------------------------------- */
/* Checks shared by the text and the struct */

static cs_status check_polygon(int64_t n, const double *p, cs_error *err)
{
    if (n < 3) return cs_error_set(err, CS_ERR_INVALID, "key 'polygon': needs at least 3 vertices, got %" PRId64, n);
    if (!cs_all_finite(p, 2 * (size_t)n)) return cs_error_set(err, CS_ERR_INVALID, "key 'polygon': a vertex is not finite");
    double area = 0;
    for (int64_t i = 0; i < n; ++i) {
        const double *a = p + 2 * i, *b = p + 2 * ((i + 1) % n);
        area += a[0] * b[1] - a[1] * b[0];
    }
    if (!(area > 0)) return cs_error_set(err, CS_ERR_INVALID, "key 'polygon': the polygon must be counter-clockwise (positive area)");
    return CS_OK;
}

/* Turning angles of BFF corners: one per corner, summing to 360 degrees (a closed polygon). */
static cs_status check_angles(const cs_edit_bff *b, cs_error *err)
{
    if (b->nangles != b->ncorners)
        return cs_error_set(err, CS_ERR_INVALID, "key 'angles': %" PRId64 " angles for %" PRId64 " corners", b->nangles,
                            b->ncorners);
    double sum = 0;
    for (int64_t i = 0; i < b->ncorners; ++i) sum += b->angles[i];
    if (!(fabs(sum - 360) <= 1e-6))
        return cs_error_set(err, CS_ERR_INVALID, "key 'angles': the turning angles sum to %g, not 360", sum);
    return CS_OK;
}

static cs_status check_distinct_corners(const cs_edit_bff *b, cs_error *err)
{
    for (int64_t i = 0; i < b->ncorners; ++i)
        for (int64_t j = 0; j < i; ++j)
            if (b->corners[i] == b->corners[j])
                return cs_error_set(err, CS_ERR_INVALID, "key 'corners': node %" PRId64 " is listed twice", b->corners[i]);
    return CS_OK;
}

static cs_status check_count(const key_def *k, int64_t n, cs_error *err)
{
    if (n >= k->min_count) return CS_OK;
    if (k->min_count > 1) return cs_error_set(err, CS_ERR_INVALID, "key '%s': needs at least %" PRId64 " %s", k->name, k->min_count, k->name);
    return cs_error_set(err, CS_ERR_INVALID, "missing key '%s'", k->name);
}

/* ---------------------------------------------------------------------------------- */
/* Parsing */

typedef struct parse_ctx {
    cs_edit *e;
    const key_def *keys;
} parse_ctx;

static cs_status parse_number(const key_def *k, const char *val, double *out, cs_error *err)
{
    if (!cs_parse_double(val, strlen(val), out)) return cs_error_set(err, CS_ERR_INVALID, "key '%s': '%s' is not a number", k->name, val);
    if (k->positive && !(*out > 0)) return cs_error_set(err, CS_ERR_INVALID, "key '%s': %s must be > 0", k->name, val);
    return CS_OK;
}

static cs_status parse_pair(const key_def *k, const char *val, double *out, cs_error *err)
{
    int64_t n = 0;
    if (!cs_parse_double_list(val, out, 2, &n) || n != 2)
        return cs_error_set(err, CS_ERR_INVALID, "key '%s': '%s' is not %s", k->name, val, k->what);
    return CS_OK;
}

/* Entries of a list separated by sep in val. */
static size_t list_length(const char *val, char sep)
{
    size_t n = 1;
    for (const char *p = val; *p; ++p) n += *p == sep;
    return n;
}

static cs_status parse_vertex(const char *p, size_t len, int64_t i, double *xy, cs_error *err)
{
    char pt[160];
    if (len >= sizeof pt) return cs_error_set(err, CS_ERR_INVALID, "key 'polygon': vertex %" PRId64 " is too long", i);
    memcpy(pt, p, len), pt[len] = '\0';
    int64_t n = 0;
    if (!cs_parse_double_list(pt, xy, 2, &n) || n != 2)
        return cs_error_set(err, CS_ERR_INVALID, "key 'polygon': vertex %" PRId64 " '%s' is not X,Y", i, pt);
    return CS_OK;
}

/* x1,y1;x2,y2;... (counter-clockwise, at least 3 vertices). */
static cs_status parse_polygon(const char *val, int64_t *n, double **poly, cs_error *err)
{
    *poly = cs_malloc(sizeof(double) * 2 * list_length(val, ';'));
    if (!*poly) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (const char *p = val;;) {
        const char *c = strchr(p, ';');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        cs_status st = parse_vertex(p, len, *n, *poly + 2 * *n, err);
        if (st != CS_OK) return st;
        ++*n;
        if (!c) break;
        p = c + 1;
    }
    return check_polygon(*n, *poly, err);
}

static cs_status parse_indices(const key_def *k, const char *val, int64_t *n, int64_t **out, cs_error *err)
{
    *out = cs_malloc(sizeof(int64_t) * list_length(val, ','));
    if (!*out) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    for (const char *p = val;;) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (!cs_parse_int64(p, len, 0, INT64_MAX / 4, *out + *n))
            return cs_error_set(err, CS_ERR_INVALID, "key '%s': '%.*s' is not a node index (an integer >= 0)", k->name, (int)len, p);
        ++*n;
        if (!c) break;
        p = c + 1;
    }
    return check_count(k, *n, err);
}

static cs_status parse_angles(const key_def *k, const char *val, int64_t *n, double **out, cs_error *err)
{
    size_t cap = list_length(val, ',');
    *out = cs_malloc(sizeof(double) * cap);
    if (!*out) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    if (!cs_parse_double_list(val, *out, (int64_t)cap, n))
        return cs_error_set(err, CS_ERR_INVALID, "key '%s': '%s' is not a list of numbers (degrees)", k->name, val);
    return CS_OK;
}

static cs_status parse_weights(const char *val, cs_harmonic_weights *w, cs_error *err)
{
    if (!strcmp(val, "cotan")) *w = CS_HARMONIC_COTAN;
    else if (!strcmp(val, "meanvalue")) *w = CS_HARMONIC_MEAN_VALUE;
    else return cs_error_set(err, CS_ERR_INVALID, "key 'weights': '%s' is neither 'cotan' nor 'meanvalue'", val);
    return CS_OK;
}

static cs_status parse_value(void *ctx, int key, const char *val, cs_error *err)
{
    const parse_ctx *c = ctx;
    const key_def *k = c->keys + key;
    cs_edit *e = c->e;
    if (k->sets_mode) e->bff.mode = (cs_edit_bff_mode)k->mode;
    switch (k->type) {
    case V_NUM: return parse_number(k, val, AT(e, k, double), err);
    case V_PAIR: return parse_pair(k, val, AT(e, k, double), err);
    case V_POLYGON: return parse_polygon(val, AT(e, k, int64_t), ARRAY(e, k, double), err);
    case V_WEIGHTS: return parse_weights(val, AT(e, k, cs_harmonic_weights), err);
    case V_SHAPE:
        if (strcmp(val, "disk") != 0) return cs_error_set(err, CS_ERR_INVALID, "key 'shape': '%s' is not 'disk'", val);
        return CS_OK;
    case V_INDICES: return parse_indices(k, val, AT(e, k, int64_t), ARRAY(e, k, int64_t), err);
    case V_ANGLES: return parse_angles(k, val, AT(e, k, int64_t), ARRAY(e, k, double), err);
    }
    return CS_OK;
}

/* Which BFF keys go together: one target, and each optional key with its own target. */
static cs_status bff_rules(const bool *seen, cs_error *err)
{
    bool shape = seen[0], corners = seen[1], angles = seen[2], scale = seen[3], gradient = seen[4];
    if ((shape ? 1 : 0) + (corners ? 1 : 0) + (scale ? 1 : 0) > 1)
        return cs_error_set(err, CS_ERR_INVALID, "give one of 'shape', 'corners' and 'scale'");
    if (angles && !corners) return cs_error_set(err, CS_ERR_INVALID, "key 'angles' needs 'corners'");
    if (gradient && !scale) return cs_error_set(err, CS_ERR_INVALID, "key 'gradient' needs 'scale'");
    return CS_OK;
}

/* After the items: required keys, combinations, then the struct's own checks. */
static cs_status parse_finish(const cs_edit *e, const key_def *keys, const bool *seen, cs_error *err)
{
    for (int i = 0; keys[i].name; ++i)
        if (keys[i].required && !seen[i]) return cs_error_set(err, CS_ERR_INVALID, "missing key '%s'", keys[i].name);
    cs_status st = e->kind == CS_EDIT_BFF ? bff_rules(seen, err) : CS_OK;
    return st == CS_OK ? cs_edit_check(e, err) : st;
}

cs_status cs_edit_parse(const char *spec, cs_edit *out, cs_error *err)
{
    if (!spec || !out) return cs_error_set(err, CS_ERR_INVALID, "edit: NULL argument");
    const char *body = NULL, *kinds[NKINDS];
    for (int k = 0; k < NKINDS; ++k) kinds[k] = cs_edit_kind_name((cs_edit_kind)k);
    int kind = csi_spec_kind(spec, kinds, NKINDS, &body, err);
    if (kind < 0) return CS_ERR_INVALID;
    *out = cs_edit_def_default((cs_edit_kind)kind);
    const key_def *keys = kind_keys[kind];
    const char *names[MAX_KEYS];
    key_names(keys, names);
    bool seen[MAX_KEYS] = {false};
    parse_ctx c = {out, keys};
    cs_status st = csi_spec_items(body, CSI_SPEC_LISTS, cs_edit_kind_name(out->kind), names, seen, parse_value, &c, err);
    if (st == CS_OK) st = parse_finish(out, keys, seen, err);
    if (st != CS_OK) cs_edit_free(out);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Checking a struct (edits built in code as well as parsed ones) */

/* Same value, NaN equal to NaN (an unset optional key). */
static bool same_number(double a, double b) { return (isnan(a) && isnan(b)) || a == b; }

static cs_status check_number(const key_def *k, double v, double dflt, cs_error *err)
{
    if (isnan(v) && isnan(dflt)) return k->required ? cs_error_set(err, CS_ERR_INVALID, "missing key '%s'", k->name) : CS_OK;
    if (!isfinite(v)) return cs_error_set(err, CS_ERR_INVALID, "key '%s': %g is not a finite number", k->name, v);
    if (k->positive && !(v > 0)) return cs_error_set(err, CS_ERR_INVALID, "key '%s': %g must be > 0", k->name, v);
    return CS_OK;
}

static cs_status check_indices(const key_def *k, int64_t n, const int64_t *v, cs_error *err)
{
    cs_status st = check_count(k, n, err);
    if (st == CS_OK && n > 0 && !v) st = cs_error_set(err, CS_ERR_INVALID, "key '%s': no array", k->name);
    for (int64_t i = 0; i < n && st == CS_OK; ++i)
        if (v[i] < 0) st = cs_error_set(err, CS_ERR_INVALID, "key '%s': %" PRId64 " is not a node index (an integer >= 0)", k->name, v[i]);
    return st;
}

static cs_status check_key(const cs_edit *e, const cs_edit *dflt, const key_def *k, cs_error *err)
{
    switch (k->type) {
    case V_NUM: return check_number(k, *AT(e, k, const double), *AT(dflt, k, const double), err);
    case V_PAIR:
        if (!cs_all_finite(AT(e, k, const double), 2)) return cs_error_set(err, CS_ERR_INVALID, "key '%s': not finite", k->name);
        return CS_OK;
    case V_POLYGON: return check_polygon(*AT(e, k, const int64_t), *ARRAY(e, k, double), err);
    case V_WEIGHTS: {
        cs_harmonic_weights w = *AT(e, k, const cs_harmonic_weights);
        if (w != CS_HARMONIC_COTAN && w != CS_HARMONIC_MEAN_VALUE)
            return cs_error_set(err, CS_ERR_INVALID, "key 'weights': unknown weights %d", (int)w);
        return CS_OK;
    }
    case V_SHAPE: return CS_OK;
    case V_INDICES: return check_indices(k, *AT(e, k, const int64_t), *ARRAY(e, k, int64_t), err);
    case V_ANGLES: {
        int64_t n = *AT(e, k, const int64_t);
        if (n > 0 && (!*ARRAY(e, k, double) || !cs_all_finite(*ARRAY(e, k, double), (size_t)n)))
            return cs_error_set(err, CS_ERR_INVALID, "key '%s': not finite", k->name);
        return CS_OK;
    }
    }
    return CS_OK;
}

static cs_status check_bff(const cs_edit_bff *b, cs_error *err)
{
    if (b->mode != CS_EDIT_BFF_DISK && b->mode != CS_EDIT_BFF_CORNERS && b->mode != CS_EDIT_BFF_SCALE)
        return cs_error_set(err, CS_ERR_INVALID, "unknown BFF mode %d", (int)b->mode);
    if (b->mode != CS_EDIT_BFF_CORNERS) return CS_OK;
    cs_status st = b->nangles > 0 ? check_angles(b, err) : CS_OK;
    return st == CS_OK ? check_distinct_corners(b, err) : st;
}

cs_status cs_edit_check(const cs_edit *e, cs_error *err)
{
    if (!e) return cs_error_set(err, CS_ERR_INVALID, "edit: NULL argument");
    if ((unsigned)e->kind >= NKINDS) return cs_error_set(err, CS_ERR_INVALID, "unknown edit kind %d", (int)e->kind);
    cs_status st = e->kind == CS_EDIT_BFF ? check_bff(&e->bff, err) : CS_OK;
    if (st != CS_OK) return st;
    const cs_edit dflt = cs_edit_def_default(e->kind);
    for (const key_def *k = kind_keys[e->kind]; k->name && st == CS_OK; ++k)
        if (key_active(e, k)) st = check_key(e, &dflt, k, err);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Formatting */

/* Whether format writes key k of e: a key that selects the mode or is required always, any
 * other when it differs from the default (NaN: unset). */
static bool key_written(const cs_edit *e, const cs_edit *dflt, const key_def *k)
{
    if (!key_active(e, k) || k->type == V_SHAPE) return false;
    if (k->sets_mode || k->required) return true;
    switch (k->type) {
    case V_NUM: return !same_number(*AT(e, k, const double), *AT(dflt, k, const double));
    case V_PAIR: {
        const double *v = AT(e, k, const double), *d = AT(dflt, k, const double);
        return !same_number(v[0], d[0]) || !same_number(v[1], d[1]);
    }
    case V_WEIGHTS: return *AT(e, k, const cs_harmonic_weights) != *AT(dflt, k, const cs_harmonic_weights);
    default: return *AT(e, k, const int64_t) > 0;
    }
}

static void write_numbers(csi_text *t, const double *v, int64_t n, const char *sep)
{
    for (int64_t i = 0; i < n; ++i) {
        if (i) csi_text_add(t, "%s", sep);
        csi_text_number(t, v[i]);
    }
}

static void write_value(csi_text *t, const cs_edit *e, const key_def *k)
{
    switch (k->type) {
    case V_NUM: csi_text_number(t, *AT(e, k, const double)); break;
    case V_PAIR: write_numbers(t, AT(e, k, const double), 2, ","); break;
    case V_POLYGON:
        for (int64_t i = 0; i < *AT(e, k, const int64_t); ++i) {
            if (i) csi_text_add(t, ";");
            write_numbers(t, *ARRAY(e, k, double) + 2 * i, 2, ",");
        }
        break;
    case V_WEIGHTS: csi_text_add(t, "%s", *AT(e, k, const cs_harmonic_weights) == CS_HARMONIC_MEAN_VALUE ? "meanvalue" : "cotan"); break;
    case V_SHAPE: csi_text_add(t, "disk"); break;
    case V_INDICES:
        for (int64_t i = 0; i < *AT(e, k, const int64_t); ++i) csi_text_add(t, "%s%" PRId64, i ? "," : "", (*ARRAY(e, k, int64_t))[i]);
        break;
    case V_ANGLES: write_numbers(t, *ARRAY(e, k, double), *AT(e, k, const int64_t), ","); break;
    }
}

char *cs_edit_format(const cs_edit *e, cs_error *err)
{
    if (cs_edit_check(e, err) != CS_OK) return NULL;
    const cs_edit dflt = cs_edit_def_default(e->kind);
    csi_text t = {NULL, 0, 0, false};
    csi_text_add(&t, "%s", cs_edit_kind_name(e->kind));
    char sep = ':';
    for (const key_def *k = kind_keys[e->kind]; k->name; ++k)
        if (key_written(e, &dflt, k)) {
            csi_text_add(&t, "%c%s=", sep, k->name);
            write_value(&t, e, k);
            sep = ',';
        }
    if (t.failed) {
        cs_free(t.s);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    return t.s;
}

/* ---------------------------------------------------------------------------------- */
/* Polar-rectangle edits: every value one number */

typedef struct polar_key {
    const char *name;
    size_t off;
    bool degrees;  /* written in degrees, stored in radians */
    bool required;
    bool positive; /* "key '...' must be > 0" after the required keys */
} polar_key;

#define PK(n, f, deg, req, pos) {n, offsetof(cs_polar_edit, f), deg, req, pos}
static const polar_key polar_keys[][5] = {
    [CS_POLAR_RBF] = {PK("strength", strength, false, true, false), PK("extent", extent, false, true, true),
                      PK("theta", theta, true, false, false), PK("rho", rho, false, false, false), {NULL, 0, 0, 0, 0}},
    [CS_POLAR_PROFILE] = {PK("power", power, false, true, true), {NULL, 0, 0, 0, 0}},
    [CS_POLAR_TWIST] = {PK("angle", tau, true, true, false), {NULL, 0, 0, 0, 0}},
};
#undef PK
static const char *const polar_kinds[] = {[CS_POLAR_RBF] = "rbf", [CS_POLAR_PROFILE] = "profile", [CS_POLAR_TWIST] = "twist"};

typedef struct polar_ctx {
    cs_polar_edit *e;
    const polar_key *keys;
} polar_ctx;

static cs_status polar_value(void *ctx, int key, const char *val, cs_error *err)
{
    const polar_ctx *c = ctx;
    const polar_key *k = c->keys + key;
    double v = 0;
    if (!cs_parse_double(val, strlen(val), &v))
        return cs_error_set(err, CS_ERR_INVALID, "key '%s': '%s' is not a number", k->name, val);
    *(double *)((char *)c->e + k->off) = k->degrees ? v * CS_PI / 180 : v;
    return CS_OK;
}

cs_status cs_polar_edit_parse(const char *spec, cs_polar_edit *out, cs_error *err)
{
    if (!spec || !out) return cs_error_set(err, CS_ERR_INVALID, "polar edit: NULL argument");
    memset(out, 0, sizeof *out);
    const char *body = NULL;
    int kind = csi_spec_kind(spec, polar_kinds, 3, &body, err);
    if (kind < 0) return CS_ERR_INVALID;
    out->kind = (cs_polar_edit_kind)kind;
    const polar_key *keys = polar_keys[kind];
    const char *names[5];
    int n = 0;
    for (; keys[n].name; ++n) names[n] = keys[n].name;
    names[n] = NULL;
    bool seen[5] = {false};
    polar_ctx c = {out, keys};
    cs_status st = csi_spec_items(body, CSI_SPEC_SINGLE, polar_kinds[kind], names, seen, polar_value, &c, err);
    for (int i = 0; i < n && st == CS_OK; ++i)
        if (keys[i].required && !seen[i]) st = cs_error_set(err, CS_ERR_INVALID, "missing key '%s'", keys[i].name);
    for (int i = 0; i < n && st == CS_OK; ++i)
        if (keys[i].positive && !(*(double *)((char *)out + keys[i].off) > 0))
            st = cs_error_set(err, CS_ERR_INVALID, "key '%s' must be > 0", keys[i].name);
    return st;
}
