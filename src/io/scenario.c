/* Loading and validation of "cshell.scenario/1" files (see include/cshell/scenario_format.h and
 * docs/formats.md). Reading goes top-down in file order; every check reports the JSON
 * path of the offending field. The rods, their problems and initial states are built
 * here too, so that loading catches every input error before any solving starts. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/scenario_format.h"
#include "io/json_read.h"
#include "io/material_section.h"

/* A rod with the storage behind its public view. The view comes first: its name is then
 * the record's first member, as for materials and sections (lookup by name relies on it). */
typedef struct scn_rod {
    cs_scenario_rod view;
    char *name;
    int64_t material;          /* index into materials */
    int64_t *edge_section;     /* ne indices into sections */
    const char **section_name; /* ne names (borrowed from sections) */
    const cs_section **edge_sec; /* ne sections (borrowed from sections) */
    double *rest;              /* 3 nv */
    double *initial;           /* nvars */
    cs_scenario_support *supports;
    cs_scenario_force *forces;
    cs_scenario_couple *couples;
    cs_rod *rod;
    cs_rod_problem *problem;
} scn_rod;

struct cs_scenario {
    char *name;
    double gravity[3];
    cs_newton_def newton;
    int64_t nmaterials, nsections, nrods;
    csi_scn_material *materials;
    csi_scn_section *sections;
    scn_rod *rods;
    cs_scenario_rod *views; /* nrods: the rods' views, contiguous for def */
    cs_scenario_def def;    /* the definition lent to the solver */
};

#define CS_SCENARIO_FORMAT "cshell.scenario/1"
/* Generator limit: far beyond any useful rod, but stops typos like 1e9. */
#define CS_MAX_EDGES 1000000

/* ---------------------------------------------------------------------------------- */
/* Solver options (materials and sections: io/material_section.c) */

static cs_status scn_read_solver(csi_json_reader *r, const json_t *root, cs_newton_def *nd)
{
    static const char *const keys[] = {"max_iterations", "tolerance", "abs_tolerance", "verbose",
                                       NULL};
    *nd = cs_newton_def_default();
    const json_t *v = NULL;
    cs_status st = csi_json_object(r, root, "solver", false, &v);
    if (st != CS_OK || !v) return st;
    size_t mark = csi_json_push_key(r, "solver");
    int64_t iters = nd->max_iter;
    st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_integer(r, v, "max_iterations", false, 1, 1000000, &iters);
    if (st == CS_OK) st = csi_json_positive(r, v, "tolerance", false, &nd->gtol_rel);
    if (st == CS_OK) st = csi_json_positive(r, v, "abs_tolerance", false, &nd->gtol_abs);
    if (st == CS_OK) st = csi_json_bool(r, v, "verbose", false, &nd->verbose);
    nd->max_iter = (int)iters;
    csi_json_pop(r, mark);
    return st;
}

/* Shear modulus from exactly one of G and nu (G = E / (2 (1 + nu)), nu in (-1, 1/2)). */

/* ---------------------------------------------------------------------------------- */
/* Rod shape: explicit points or a generator */

static cs_status scn_alloc_points(csi_json_reader *r, int64_t nv, double **out)
{
    *out = cs_malloc(sizeof(double) * 3 * (size_t)nv);
    return *out ? CS_OK : csi_scn_nomem(r);
}

/* {"line": {"from": [x,y,z], "to": [x,y,z], "edges": N}}: N equal edges. */
static cs_status scn_read_line(csi_json_reader *r, const json_t *v, double **pts, int64_t *nv)
{
    static const char *const keys[] = {"from", "to", "edges", NULL};
    double a[3], b[3];
    int64_t ne = 0;
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_vector(r, v, "from", true, 3, a);
    if (st == CS_OK) st = csi_json_vector(r, v, "to", true, 3, b);
    if (st == CS_OK) st = csi_json_integer(r, v, "edges", true, 1, CS_MAX_EDGES, &ne);
    if (st == CS_OK) st = scn_alloc_points(r, ne + 1, pts);
    if (st != CS_OK) return st;
    for (int64_t k = 0; k <= ne; ++k)
        for (int c = 0; c < 3; ++c)
            (*pts)[3 * k + c] = a[c] + (b[c] - a[c]) * (double)k / (double)ne;
    *nv = ne + 1;
    return CS_OK;
}

/* {"arc": {"center", "radius", "start_deg", "end_deg", "edges"}}: a circular arc in the plane
 * z = center[2], angles from +x towards +y; closed: the last vertex is left out (the closing edge
 * is the last of the edges). */
static cs_status scn_read_arc(csi_json_reader *r, const json_t *v, bool closed, double **pts, int64_t *nv)
{
    static const char *const keys[] = {"center", "radius", "start_deg", "end_deg", "edges", NULL};
    double c[3], radius = 0, a0 = 0, a1 = 0;
    int64_t ne = 0;
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = csi_json_vector(r, v, "center", true, 3, c);
    if (st == CS_OK) st = csi_json_positive(r, v, "radius", true, &radius);
    if (st == CS_OK) st = csi_json_number(r, v, "start_deg", true, &a0);
    if (st == CS_OK) st = csi_json_number(r, v, "end_deg", true, &a1);
    if (st == CS_OK && !(fabs(a1 - a0) > 0 && fabs(a1 - a0) <= 360))
        st = csi_json_fail_key(r, "end_deg", CS_ERR_INVALID,
                            "the arc must span more than 0 and at most 360 degrees");
    if (st == CS_OK) st = csi_json_integer(r, v, "edges", true, closed ? 3 : 1, CS_MAX_EDGES, &ne);
    if (st == CS_OK) st = scn_alloc_points(r, ne + 1, pts);
    if (st != CS_OK) return st;
    for (int64_t k = 0; k <= ne; ++k) {
        double a = (a0 + (a1 - a0) * (double)k / (double)ne) * CS_DEG;
        double *p = *pts + 3 * k;
        p[0] = c[0] + radius * cos(a);
        p[1] = c[1] + radius * sin(a);
        p[2] = c[2];
    }
    *nv = closed ? ne : ne + 1;
    return CS_OK;
}

/* Length of edge j of a polyline of nv points (closed: edge nv − 1 back to point 0). */
static double scn_edge_length(const double *p, int64_t nv, int64_t j)
{
    const double *a = p + 3 * j, *b = p + 3 * (j + 1 < nv ? j + 1 : 0);
    return hypot(hypot(b[0] - a[0], b[1] - a[1]), b[2] - a[2]);
}

/* First zero-length edge of a polyline of ne edges (relative to its total length), or -1. */
static int64_t scn_zero_edge(const double *p, int64_t nv, int64_t ne)
{
    double total = 0;
    for (int64_t j = 0; j < ne; ++j) total += scn_edge_length(p, nv, j);
    for (int64_t j = 0; j < ne; ++j)
        if (!(scn_edge_length(p, nv, j) > 1e-12 * total)) return j;
    return -1;
}

/* Coordinates beyond this (m) are refused: the rod's frames and curvatures multiply two edge
 * vectors, whose squared lengths must stay far inside the double range (about 1e308). */
#define CS_MAX_COORD 1e100

/* The polyline of rod at the current path: coordinates within ±CS_MAX_COORD. */
static cs_status scn_check_coords(csi_json_reader *r, const double *p, int64_t nv, const char *rod)
{
    for (int64_t v = 0; v < nv; ++v)
        for (int c = 0; c < 3; ++c)
            if (!(fabs(p[3 * v + c]) <= CS_MAX_COORD))
                return csi_json_fail(r, CS_ERR_INVALID,
                                     "vertex %" PRId64 " of rod '%s' has %c = %g m, beyond the ±%g m allowed "
                                     "for coordinates",
                                     v, rod, "xyz"[c], p[3 * v + c], CS_MAX_COORD);
    return CS_OK;
}

/* The polyline of rod at the current path: coordinates within bounds, no zero-length edge (ne
 * edges: nv − 1, closed nv). */
static cs_status scn_check_points(csi_json_reader *r, const double *p, int64_t nv, int64_t ne, const char *rod)
{
    cs_status st = scn_check_coords(r, p, nv, rod);
    if (st != CS_OK) return st;
    if (ne == nv && nv >= 2 && scn_edge_length(p, nv, nv - 1) == 0)
        return csi_json_fail(r, CS_ERR_INVALID,
                             "the last point of closed rod '%s' repeats the first: the closing edge joins them, "
                             "give each point once", rod);
    int64_t j = scn_zero_edge(p, nv, ne);
    if (j >= 0) return csi_json_fail(r, CS_ERR_INVALID, "edge %" PRId64 " of rod '%s' has zero length", j, rod);
    return CS_OK;
}

static cs_status scn_read_shape(csi_json_reader *r, const json_t *v, const char *rod, bool closed, double **pts,
                                   int64_t *nv)
{
    static const char *const shapes[] = {"points", "line", "arc", NULL};
    int given = -1, count = 0;
    for (int k = 0; shapes[k]; ++k)
        if (json_object_get(v, shapes[k])) given = k, ++count;
    if (count != 1)
        return csi_json_fail(r, CS_ERR_PARSE,
                          "give exactly one of 'points', 'line' or 'arc' for "
                          "the rest shape");
    if (closed && given == 1)
        return csi_json_fail_key(r, "line", CS_ERR_INVALID, "a straight line cannot be closed (rod '%s' is "
                                 "\"closed\"): give 'points' or an 'arc'", rod);
    const json_t *g = json_object_get(v, shapes[given]);
    size_t mark = csi_json_push_key(r, shapes[given]);
    cs_status st = given == 0   ? csi_json_as_points(r, g, 3, closed ? 3 : 2, pts, nv)
                   : given == 1 ? scn_read_line(r, g, pts, nv)
                                : scn_read_arc(r, g, closed, pts, nv);
    if (st == CS_OK) st = scn_check_points(r, *pts, *nv, closed ? *nv : *nv - 1, rod);
    csi_json_pop(r, mark);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Rod fields */

static cs_status scn_read_rod_sections(csi_json_reader *r, const cs_scenario *s, const json_t *v,
                                          scn_rod *rod, int64_t ne)
{
    const json_t *one = json_object_get(v, "section"), *per = json_object_get(v, "edge_sections");
    if (!one == !per)
        return csi_json_fail(r, CS_ERR_PARSE, "give exactly one of 'section' and 'edge_sections'");
    rod->edge_section = cs_malloc(sizeof(int64_t) * (size_t)ne);
    rod->section_name = cs_malloc(sizeof(char *) * (size_t)ne);
    rod->edge_sec = cs_malloc(sizeof(cs_section *) * (size_t)ne);
    if (!rod->edge_section || !rod->section_name || !rod->edge_sec) return csi_scn_nomem(r);
    cs_status st = CS_OK;
    size_t mark = csi_json_push_key(r, one ? "section" : "edge_sections");
    if (per && !json_is_array(per))
        st = csi_json_fail(r, CS_ERR_PARSE, "expected an array, got %s", csi_json_type_name(per));
    else if (per && json_array_size(per) != (size_t)ne)
        st = csi_json_fail(r, CS_ERR_INVALID, "expected %" PRId64 " names (one per edge), got %zu", ne,
                        json_array_size(per));
    for (int64_t j = 0; j < ne && st == CS_OK; ++j) {
        size_t inner = per ? csi_json_push_index(r, (size_t)j) : r->len;
        st = csi_scn_read_ref(r, per ? json_array_get(per, (size_t)j) : one, s->sections,
                             sizeof *s->sections, s->nsections, "section", &rod->edge_section[j]);
        if (st == CS_OK) rod->section_name[j] = s->sections[rod->edge_section[j]].name;
        if (st == CS_OK) rod->edge_sec[j] = s->sections[rod->edge_section[j]].section;
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* "rest_twist": one number for every interior vertex, or an array of nv - 2 (closed: nv, vertex 0
 * last) (rad). */
static cs_status scn_read_rest_twist(csi_json_reader *r, const json_t *v, int64_t nv, bool closed, double **out)
{
    const json_t *t = json_object_get(v, "rest_twist");
    if (!t) return CS_OK;
    size_t n = closed ? (size_t)nv : nv > 2 ? (size_t)(nv - 2) : 0;
    *out = cs_calloc(n ? n : 1, sizeof(double));
    if (!*out) return csi_scn_nomem(r);
    size_t mark = csi_json_push_key(r, "rest_twist");
    cs_status st;
    if (json_is_array(t)) {
        st = csi_json_as_vector(r, t, (int)n, *out);
    } else {
        double m = 0;
        st = csi_json_as_number(r, t, &m);
        for (size_t i = 0; i < n; ++i) (*out)[i] = m;
    }
    csi_json_pop(r, mark);
    return st;
}

/* "initial": {"points": nv points, "theta": ne angles}, either optional; x holds the rest
 * state on entry. */
static cs_status scn_read_initial(csi_json_reader *r, const json_t *v, const char *rod, int64_t nv,
                                     int64_t ne, double *x)
{
    static const char *const keys[] = {"points", "theta", NULL};
    const json_t *init = NULL;
    cs_status st = csi_json_object(r, v, "initial", false, &init);
    if (st != CS_OK || !init) return st;
    size_t mark = csi_json_push_key(r, "initial");
    double *pts = NULL;
    int64_t n = 0;
    const json_t *p = json_object_get(init, "points");
    st = csi_json_check_object(r, init, keys);
    if (st == CS_OK && p) {
        size_t inner = csi_json_push_key(r, "points");
        st = csi_json_as_points(r, p, 3, 0, &pts, &n);
        if (st == CS_OK && n != nv)
            st = csi_json_fail(r, CS_ERR_INVALID,
                            "expected %" PRId64 " points (one per vertex of rod "
                            "'%s'), got %" PRId64,
                            nv, rod, n);
        if (st == CS_OK) st = scn_check_points(r, pts, nv, ne, rod);
        if (st == CS_OK) memcpy(x, pts, sizeof(double) * 3 * (size_t)nv);
        csi_json_pop(r, inner);
    }
    if (st == CS_OK && json_object_get(init, "theta")) {
        size_t inner = csi_json_push_key(r, "theta");
        st = csi_json_as_vector(r, json_object_get(init, "theta"), (int)ne, x + 3 * nv);
        csi_json_pop(r, inner);
    }
    cs_free(pts);
    csi_json_pop(r, mark);
    return st;
}

/* "d2": direction of the material director d2 on the first edge (must not be parallel to it). */
static cs_status scn_read_d2(csi_json_reader *r, const json_t *v, const double *pts, double d2[3],
                                bool *given)
{
    *given = json_object_get(v, "d2") != NULL;
    if (!*given) return CS_OK;
    cs_status st = csi_json_vector(r, v, "d2", true, 3, d2);
    if (st != CS_OK) return st;
    double t[3] = {pts[3] - pts[0], pts[4] - pts[1], pts[5] - pts[2]};
    double tt = t[0] * t[0] + t[1] * t[1] + t[2] * t[2],
           dt = d2[0] * t[0] + d2[1] * t[1] + d2[2] * t[2];
    double dd = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2];
    if (!(dd - dt * dt / tt > 1e-12 * dd))
        return csi_json_fail_key(r, "d2", CS_ERR_INVALID,
                              dd > 0 ? "is parallel to the first edge" : "must not be zero");
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Supports and loads */

/* Reader of one entry of a rod's list (support or load) into item. */
typedef cs_status (*scn_item_fn)(csi_json_reader *r, const json_t *v, const scn_rod *rod, void *item);

static const char *const support_names[] = {"clamp", "pin", "displacement", "twist", NULL};
static const char *const clamp_keys[] = {"type", "end", NULL};
static const char *const pin_keys[] = {"type", "vertex", "components", NULL};
static const char *const displacement_keys[] = {"type", "vertex", "value", NULL};
static const char *const twist_keys[] = {"type", "end", "angle_deg", NULL};
static const char *const *const support_keys[] = {clamp_keys, pin_keys,
                                                     displacement_keys, twist_keys};
static const char *const load_names[] = {"force", "couple", NULL};
static const char *const force_keys[] = {"type", "vertex", "value", NULL};
static const char *const couple_keys[] = {"type", "vertex", "value", NULL};
static const char *const end_names[] = {"start", "end", NULL};

/* Check the object, read its "type" among names, then check its keys for that type. */
static cs_status scn_read_typed(csi_json_reader *r, const json_t *v, const char *const *names,
                                   const char *const *const *keys, int *type)
{
    cs_status st = csi_json_check_object(r, v, NULL);
    if (st == CS_OK) st = csi_scn_read_word(r, v, "type", names, type);
    if (st == CS_OK) st = csi_json_check_object(r, v, keys[*type]);
    return st;
}

static cs_status scn_read_vertex(csi_json_reader *r, const json_t *v, const scn_rod *rod,
                                    int64_t *vertex)
{
    cs_status st = csi_json_integer(r, v, "vertex", true, INT64_MIN, INT64_MAX, vertex);
    if (st != CS_OK) return st;
    if (*vertex >= 0 && *vertex < rod->view.nv) return CS_OK;
    return csi_json_fail_key(r, "vertex", CS_ERR_INVALID,
                          "%" PRId64 " is out of range (rod '%s' has %" PRId64 " vertices)",
                          *vertex, rod->name, rod->view.nv);
}

/* "components": a non-empty subset of "xyz", each letter at most once. */
static cs_status scn_read_components(csi_json_reader *r, const json_t *v, bool mask[3])
{
    const char *s = "xyz";
    cs_status st = csi_json_string(r, v, "components", false, &s);
    if (st != CS_OK) return st;
    mask[0] = mask[1] = mask[2] = false;
    for (const char *c = s; *c; ++c) {
        int k = *c - 'x';
        if (k < 0 || k > 2 || mask[k])
            return csi_json_fail_key(r, "components", CS_ERR_INVALID,
                                  "'%s' must be letters from \"xyz\", each at most once", s);
        mask[k] = true;
    }
    if (!*s) return csi_json_fail_key(r, "components", CS_ERR_INVALID, "must name at least one axis");
    return CS_OK;
}

static cs_status scn_read_support(csi_json_reader *r, const json_t *v, const scn_rod *rod, void *item)
{
    cs_scenario_support *sup = item;
    int type = 0;
    cs_status st = scn_read_typed(r, v, support_names, support_keys, &type);
    if (st != CS_OK) return st;
    sup->kind = (cs_scenario_support_kind)type;
    sup->mask[0] = sup->mask[1] = sup->mask[2] = true;
    if (rod->view.closed && (sup->kind == CS_SUPPORT_CLAMP || sup->kind == CS_SUPPORT_TWIST))
        return csi_json_fail_key(r, "type", CS_ERR_INVALID,
                                 "'%s' holds an end, and closed rod '%s' has none: hold it by 'pin' or "
                                 "'displacement' supports", support_names[type], rod->name);
    switch (sup->kind) {
    case CS_SUPPORT_CLAMP: return csi_scn_read_word(r, v, "end", end_names, &sup->end);
    case CS_SUPPORT_PIN:
        st = scn_read_vertex(r, v, rod, &sup->vertex);
        return st == CS_OK ? scn_read_components(r, v, sup->mask) : st;
    case CS_SUPPORT_DISPLACEMENT:
        st = scn_read_vertex(r, v, rod, &sup->vertex);
        return st == CS_OK ? csi_json_vector(r, v, "value", true, 3, sup->value) : st;
    case CS_SUPPORT_TWIST:
        st = csi_scn_read_word(r, v, "end", end_names, &sup->end);
        if (st == CS_OK) st = csi_json_number(r, v, "angle_deg", true, &sup->angle);
        sup->angle *= CS_DEG;
        return st;
    }
    return CS_OK;
}

/* One entry of "loads" as read: a force (type 0) or a couple (type 1), split by scn_split_loads. */
typedef struct scn_load {
    int type;
    int64_t vertex;
    double value[3];
} scn_load;

static cs_status scn_read_load(csi_json_reader *r, const json_t *v, const scn_rod *rod, void *item)
{
    scn_load *l = item;
    static const char *const *const keys[] = {force_keys, couple_keys};
    cs_status st = scn_read_typed(r, v, load_names, keys, &l->type);
    if (st == CS_OK) st = scn_read_vertex(r, v, rod, &l->vertex);
    if (st == CS_OK) st = csi_json_vector(r, v, "value", true, 3, l->value);
    return st;
}

/* An optional array of entries of the given size, each read by one reader. */

static cs_status scn_read_list(csi_json_reader *r, const json_t *v, const char *key, size_t size,
                                  const scn_rod *rod, scn_item_fn read, void **out,
                                  int64_t *count)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, v, key, false, &arr);
    if (st != CS_OK || !arr) return st;
    size_t n = json_array_size(arr);
    char *items = cs_calloc(n ? n : 1, size);
    if (!items) return csi_scn_nomem(r);
    *out = items;
    size_t mark = csi_json_push_key(r, key);
    for (size_t i = 0; i < n && st == CS_OK; ++i) {
        size_t inner = csi_json_push_index(r, i);
        st = read(r, json_array_get(arr, i), rod, items + i * size);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    *count = (int64_t)n;
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Load magnitudes (docs/formats.md, Loads) */

/* A load may not exceed this many times the rod's smallest axial stiffness E·A: the axial
 * strain it would cause if carried in tension. Beyond strains of order 1 the linear elastic rod
 * means nothing; the margin of 1000 keeps every accepted load far from the double range while
 * rejecting magnitudes that overflow the energy (-f·x) or its gradient. With the stiffnesses in
 * [CS_ROD_STIFFNESS_MIN, CS_ROD_STIFFNESS_MAX] and coordinates within CS_MAX_COORD, an accepted
 * load's work stays below 1e103 N times 1e100 m. */
#define CS_LOAD_MAX_STRAIN 1e3

/* Smallest axial stiffness E·A (N), mass (kg) and rest length (m) of a rod. */
static void scn_rod_scales(const cs_scenario *s, const scn_rod *rod, double *ea_min, double *mass, double *length)
{
    double ea = INFINITY, m = 0, len = 0;
    for (int64_t j = 0; j < rod->view.ne; ++j) {
        cs_rod_edge_props p = csi_scn_edge_props(&s->materials[rod->material], s->sections[rod->edge_section[j]].section);
        double l = scn_edge_length(rod->rest, rod->view.nv, j);
        ea = fmin(ea, p.EA), m += p.rhoA * l, len += l;
    }
    *ea_min = ea, *mass = m;
    if (length) *length = len;
}

/* Fail at the current path when a load of magnitude f (N) is too large for the rod; what names
 * the load in the message ("|F|", "the weight"). */
static cs_status scn_check_magnitude(csi_json_reader *r, const cs_scenario *s, const scn_rod *rod, double f,
                                     const char *what)
{
    double ea = 0, mass = 0;
    scn_rod_scales(s, rod, &ea, &mass, NULL);
    if (!(f <= CS_LOAD_MAX_STRAIN * ea))
        return csi_json_fail(r, CS_ERR_INVALID,
                             "%s = %.4g N is too large for rod '%s': more than %g times its smallest axial "
                             "stiffness E·A = %.4g N (an axial strain of %.3g)",
                             what, f, rod->name, CS_LOAD_MAX_STRAIN, ea, f / ea);
    return CS_OK;
}

/* Every load of the rod within the bounds (loads[k].value): a force as above, a couple |M| as the
 * force |M| / L over the rod's rest length L (the couple of such a force pair across the rod). */
static cs_status scn_check_loads(csi_json_reader *r, const cs_scenario *s, const scn_rod *rod, const scn_load *loads,
                                 int64_t n)
{
    cs_status st = CS_OK;
    double ea = 0, mass = 0, len = 0;
    scn_rod_scales(s, rod, &ea, &mass, &len);
    size_t mark = csi_json_push_key(r, "loads");
    for (int64_t k = 0; k < n && st == CS_OK; ++k) {
        const double *f = loads[k].value;
        double a = hypot(hypot(f[0], f[1]), f[2]);
        size_t inner = csi_json_push_index(r, (size_t)k);
        size_t key = csi_json_push_key(r, "value");
        if (loads[k].type == 0) st = scn_check_magnitude(r, s, rod, a, "|F|");
        else if (!(a <= CS_LOAD_MAX_STRAIN * ea * len))
            st = csi_json_fail(r, CS_ERR_INVALID,
                               "|M| = %.4g N m is too large for rod '%s': more than %g times its smallest axial "
                               "stiffness E·A = %.4g N times its length %.4g m",
                               a, rod->name, CS_LOAD_MAX_STRAIN, ea, len);
        csi_json_pop(r, key);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* The loads as read, split into the rod's forces and couples (in file order each). */
static cs_status scn_split_loads(csi_json_reader *r, scn_rod *rod, const scn_load *loads, int64_t n)
{
    rod->forces = cs_calloc((size_t)(n ? n : 1), sizeof *rod->forces);
    rod->couples = cs_calloc((size_t)(n ? n : 1), sizeof *rod->couples);
    if (!rod->forces || !rod->couples) return csi_scn_nomem(r);
    for (int64_t k = 0; k < n; ++k) {
        if (loads[k].type == 0) {
            cs_scenario_force *f = &rod->forces[rod->view.nforces++];
            f->vertex = loads[k].vertex;
            memcpy(f->value, loads[k].value, sizeof f->value);
        } else {
            cs_scenario_couple *c = &rod->couples[rod->view.ncouples++];
            c->vertex = loads[k].vertex;
            memcpy(c->value, loads[k].value, sizeof c->value);
        }
    }
    return CS_OK;
}

/* The weight of every rod within the bounds (top-level gravity). */
static cs_status scn_check_weights(csi_json_reader *r, const cs_scenario *s)
{
    double g = hypot(hypot(s->gravity[0], s->gravity[1]), s->gravity[2]);
    if (g == 0) return CS_OK;
    cs_status st = CS_OK;
    size_t mark = csi_json_push_key(r, "gravity");
    for (int64_t i = 0; i < s->nrods && st == CS_OK; ++i) {
        const scn_rod *rod = &s->rods[i];
        double ea = 0, w = 0;
        scn_rod_scales(s, rod, &ea, &w, NULL);
        st = scn_check_magnitude(r, s, rod, w * g, "the weight");
    }
    csi_json_pop(r, mark);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Building a rod, its initial state and its problem */


/* Move the initial state by the prescribed displacements and end twists (in file order). */
static cs_status scn_apply_prescribed(csi_json_reader *r, scn_rod *rod)
{
    int64_t nv = rod->view.nv, ne = rod->view.ne;
    double *x = rod->initial;
    cs_status st = CS_OK;
    size_t mark = csi_json_push_key(r, "supports");
    for (int64_t k = 0; k < rod->view.nsupports && st == CS_OK; ++k) {
        const cs_scenario_support *sup = &rod->supports[k];
        size_t inner = csi_json_push_index(r, (size_t)k);
        if (sup->kind == CS_SUPPORT_TWIST) x[3 * nv + (sup->end ? ne - 1 : 0)] += sup->angle;
        if (sup->kind == CS_SUPPORT_DISPLACEMENT) {
            for (int c = 0; c < 3; ++c) x[3 * sup->vertex + c] += sup->value[c];
            size_t key = csi_json_push_key(r, "value");
            st = scn_check_coords(r, x, nv, rod->name);
            csi_json_pop(r, key);
            int64_t j = st == CS_OK ? scn_zero_edge(x, nv, ne) : -1;
            if (j >= 0)
                st = csi_json_fail(r, CS_ERR_INVALID,
                                "the displacement makes edge %" PRId64 " of rod '%s' zero-length",
                                j, rod->name);
        }
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* Register the supports and loads with the rod problem (state values are the initial ones). */
static cs_status scn_setup_problem(scn_rod *rod, const double gravity[3], cs_error *e)
{
    cs_rod_problem *p = rod->problem;
    cs_status st = cs_rod_problem_set_gravity(p, gravity, e);
    for (int64_t k = 0; k < rod->view.nsupports && st == CS_OK; ++k) {
        const cs_scenario_support *sup = &rod->supports[k];
        if (sup->kind == CS_SUPPORT_CLAMP || sup->kind == CS_SUPPORT_TWIST)
            st = cs_rod_problem_clamp(p, sup->end, e);
        else
            st = cs_rod_problem_pin(p, sup->vertex, sup->mask, e);
    }
    for (int64_t k = 0; k < rod->view.nforces && st == CS_OK; ++k)
        st = cs_rod_problem_add_force(p, rod->forces[k].vertex, rod->forces[k].value, e);
    for (int64_t k = 0; k < rod->view.ncouples && st == CS_OK; ++k)
        st = cs_rod_problem_add_couple(p, rod->couples[k].vertex, rod->couples[k].value, e);
    return st;
}

static cs_status scn_build_rod(csi_json_reader *r, const cs_scenario *s, scn_rod *rod, const double *d2,
                                  const double *rest_twist)
{
    int64_t nv = rod->view.nv, ne = rod->view.ne;
    cs_rod_edge_props *props = cs_malloc(sizeof *props * (size_t)ne);
    if (!props) return csi_scn_nomem(r);
    for (int64_t j = 0; j < ne; ++j)
        props[j] = csi_scn_edge_props(&s->materials[rod->material],
                                     s->sections[rod->edge_section[j]].section);
    cs_rod_def def = cs_rod_def_default();
    def.nv = nv;
    def.closed = rod->view.closed;
    def.rest_points = rod->rest;
    def.rest_d2 = d2;
    def.rest_twist = rest_twist;
    def.props = props;
    cs_error e;
    cs_error_clear(&e);
    rod->rod = cs_rod_create(&def, &e);
    cs_free(props);
    if (rod->rod) rod->problem = cs_rod_problem_create(rod->rod, &e);
    if (rod->problem && cs_rod_set_state(rod->rod, rod->initial, &e) == CS_OK &&
        scn_setup_problem(rod, s->gravity, &e) == CS_OK)
        return CS_OK;
    return csi_json_fail(r, e.status ? e.status : CS_ERR_INVALID, "%s", e.message);
}

/* Name (unique: checked by scn_check_names), material (with a density when gravity is on). */
static cs_status scn_read_rod_head(csi_json_reader *r, const cs_scenario *s, const json_t *v, scn_rod *rod)
{
    const char *name = NULL;
    cs_status st = csi_json_string(r, v, "name", true, &name); /* unique: scn_check_names */
    if (st != CS_OK) return st;
    rod->name = cs_strdup(name);
    if (!rod->name) return csi_scn_nomem(r);
    const json_t *mat = json_object_get(v, "material");
    if (!mat) return csi_json_fail_key(r, "material", CS_ERR_PARSE, "required field is missing");
    size_t mark = csi_json_push_key(r, "material");
    st = csi_scn_read_ref(r, mat, s->materials, sizeof *s->materials, s->nmaterials, "material",
                         &rod->material);
    bool gravity = s->gravity[0] != 0 || s->gravity[1] != 0 || s->gravity[2] != 0;
    if (st == CS_OK && gravity && !(s->materials[rod->material].density > 0))
        st = csi_json_fail(r, CS_ERR_INVALID, "material '%s' has no density, which gravity needs",
                        s->materials[rod->material].name);
    csi_json_pop(r, mark);
    return st;
}

static cs_status scn_read_rod_body(csi_json_reader *r, const cs_scenario *s, const json_t *v, scn_rod *rod)
{
    static const char *const keys[] = {
        "name", "points",     "line",    "arc",      "material", "section", "edge_sections",
        "d2",   "rest_twist", "initial", "supports", "loads",    "closed",  NULL};
    double d2[3], *twist = NULL;
    bool has_d2 = false, closed = false;
    int64_t nv = 0, nloads = 0;
    scn_load *loads = NULL;
    cs_status st = csi_json_check_object(r, v, keys);
    if (st == CS_OK) st = scn_read_rod_head(r, s, v, rod);
    if (st == CS_OK) st = csi_json_bool(r, v, "closed", false, &closed);
    rod->view.closed = closed;
    if (st == CS_OK) st = scn_read_shape(r, v, rod->name, closed, &rod->rest, &nv);
    rod->view.nv = nv;
    rod->view.ne = closed ? nv : nv - 1;
    if (st == CS_OK) st = scn_read_rod_sections(r, s, v, rod, rod->view.ne);
    if (st == CS_OK) st = scn_read_d2(r, v, rod->rest, d2, &has_d2);
    if (st == CS_OK) st = scn_read_rest_twist(r, v, nv, closed, &twist);
    if (st == CS_OK) {
        rod->initial = cs_calloc((size_t)(3 * nv + rod->view.ne), sizeof(double));
        if (!rod->initial)
            st = csi_scn_nomem(r);
        else
            memcpy(rod->initial, rod->rest, sizeof(double) * 3 * (size_t)nv);
    }
    if (st == CS_OK) st = scn_read_initial(r, v, rod->name, nv, rod->view.ne, rod->initial);
    if (st == CS_OK)
        st = scn_read_list(r, v, "supports", sizeof *rod->supports, rod, scn_read_support,
                              (void **)&rod->supports, &rod->view.nsupports);
    if (st == CS_OK)
        st = scn_read_list(r, v, "loads", sizeof *loads, rod, scn_read_load, (void **)&loads, &nloads);
    if (st == CS_OK) st = scn_check_loads(r, s, rod, loads, nloads);
    if (st == CS_OK) st = scn_split_loads(r, rod, loads, nloads);
    if (st == CS_OK) st = scn_apply_prescribed(r, rod);
    if (st == CS_OK) st = scn_build_rod(r, s, rod, has_d2 ? d2 : NULL, twist);
    cs_free(twist);
    cs_free(loads);
    return st;
}

/* Publish the storage through the rod's read-only view. */
static void scn_fill_view(const cs_scenario *s, scn_rod *rod)
{
    cs_scenario_rod *w = &rod->view;
    w->name = rod->name;
    w->material = s->materials[rod->material].name;
    w->sections = rod->section_name;
    w->rest_points = rod->rest;
    w->initial = rod->initial;
    w->supports = rod->supports;
    w->forces = rod->forces;
    w->couples = rod->couples;
    w->rod = rod->rod;
    w->problem = rod->problem;
    w->youngs = s->materials[rod->material].E;
    w->shear = s->materials[rod->material].G;
    w->yield_stress = s->materials[rod->material].yield_stress;
    w->edge_sections = rod->edge_sec;
}

/* The definition: the rods' views side by side, name, gravity and Newton options. */
static cs_status scn_fill_def(csi_json_reader *r, cs_scenario *s)
{
    s->views = cs_calloc((size_t)s->nrods, sizeof *s->views);
    if (!s->views) return csi_scn_nomem(r);
    for (int64_t i = 0; i < s->nrods; ++i) s->views[i] = s->rods[i].view;
    s->def = cs_scenario_def_default();
    s->def.name = s->name;
    memcpy(s->def.gravity, s->gravity, sizeof s->def.gravity);
    s->def.newton = s->newton;
    s->def.nrods = s->nrods;
    s->def.rods = s->views;
    return CS_OK;
}

/* A rod's name and its position in the rods array, for the duplicate check. */
typedef struct scn_name {
    const char *name;
    size_t index;
} scn_name;

static int scn_cmp_name(const void *a, const void *b)
{
    const scn_name *x = a, *y = b;
    int c = strcmp(x->name, y->name);
    return c ? c : (x->index > y->index) - (x->index < y->index);
}

/* Before any rod is built (which meshes nothing but allocates and checks a lot per rod): every
 * rod is an object with a string name, and no name repeats; sorting keeps this O(n log n), and a
 * duplicate is reported at its first repetition in file order, as a rod-by-rod check would. */
static cs_status scn_check_names(csi_json_reader *r, const json_t *arr, size_t n)
{
    scn_name *names = cs_malloc(n * sizeof *names);
    if (!names) return csi_scn_nomem(r);
    cs_status st = CS_OK;
    for (size_t i = 0; i < n && st == CS_OK; ++i) {
        size_t mark = csi_json_push_index(r, i);
        const json_t *v = json_array_get(arr, i);
        st = csi_json_check_object(r, v, NULL);
        if (st == CS_OK) st = csi_json_string(r, v, "name", true, &names[i].name);
        names[i].index = i;
        csi_json_pop(r, mark);
    }
    if (st == CS_OK) {
        qsort(names, n, sizeof *names, scn_cmp_name);
        size_t first = n, other = 0;
        for (size_t k = 1; k < n; ++k)
            if (strcmp(names[k].name, names[k - 1].name) == 0 && (k < 2 || strcmp(names[k].name, names[k - 2].name)) &&
                names[k].index < first)
                first = names[k].index, other = names[k - 1].index;
        if (first < n) {
            size_t mark = csi_json_push_index(r, first);
            st = csi_json_fail_key(r, "name", CS_ERR_INVALID, "'%s' is already the name of rods[%zu]",
                                   json_string_value(json_object_get(json_array_get(arr, first), "name")), other);
            csi_json_pop(r, mark);
        }
    }
    cs_free(names);
    return st;
}

static cs_status scn_read_rods(csi_json_reader *r, const json_t *root, cs_scenario *s)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "rods", true, &arr);
    if (st != CS_OK) return st;
    size_t n = json_array_size(arr);
    if (n == 0) return csi_json_fail_key(r, "rods", CS_ERR_INVALID, "must contain at least one rod");
    size_t top = csi_json_push_key(r, "rods");
    st = scn_check_names(r, arr, n);
    csi_json_pop(r, top);
    if (st != CS_OK) return st;
    s->rods = cs_calloc(n, sizeof *s->rods);
    if (!s->rods) return csi_scn_nomem(r);
    size_t mark = csi_json_push_key(r, "rods");
    for (size_t i = 0; i < n && st == CS_OK; ++i) {
        size_t inner = csi_json_push_index(r, i);
        s->nrods = (int64_t)i + 1;
        st = scn_read_rod_body(r, s, json_array_get(arr, i), &s->rods[i]);
        if (st == CS_OK) scn_fill_view(s, &s->rods[i]);
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st == CS_OK ? scn_check_weights(r, s) : st;
}

/* ---------------------------------------------------------------------------------- */
/* Top level */

/* Default scenario name: the source's file name without directory and ".json". */
static char *scn_default_name(const char *source)
{
    const char *base = strrchr(source, '/');
    base = base ? base + 1 : source;
    char *name = cs_strdup(base);
    size_t n = name ? strlen(name) : 0;
    if (n > 5 && strcmp(name + n - 5, ".json") == 0) name[n - 5] = '\0';
    return name;
}

static cs_status scn_read_head(csi_json_reader *r, const json_t *root, cs_scenario *s)
{
    static const char *const keys[] = {"format",  "name",   "description", "materials", "sections",
                                       "gravity", "solver", "rods",        NULL};
    const char *format = NULL, *name = NULL, *description = NULL;
    cs_status st = csi_json_check_object(r, root, NULL);
    /* the format first: a wrong kind of file should say so, not list unknown keys */
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_SCENARIO_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')",
                            format, CS_SCENARIO_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_string(r, root, "name", false, &name);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &description);
    if (st == CS_OK) st = csi_json_vector(r, root, "gravity", false, 3, s->gravity);
    if (st == CS_OK) st = scn_read_solver(r, root, &s->newton);
    if (st != CS_OK) return st;
    s->name = name ? cs_strdup(name) : scn_default_name(r->source);
    return s->name ? CS_OK : csi_scn_nomem(r);
}

static cs_status scn_read(csi_json_reader *r, const json_t *root, cs_scenario *s)
{
    cs_status st = scn_read_head(r, root, s);
    if (st == CS_OK)
        st = csi_scn_read_named(r, root, "materials", sizeof *s->materials, csi_scn_read_material,
                               (void **)&s->materials, &s->nmaterials);
    if (st == CS_OK)
        st = csi_scn_read_named(r, root, "sections", sizeof *s->sections, csi_scn_read_section,
                               (void **)&s->sections, &s->nsections);
    if (st == CS_OK) st = scn_read_rods(r, root, s);
    if (st == CS_OK) st = scn_fill_def(r, s);
    return st;
}

cs_scenario *cs_scenario_parse(const char *text, const char *source, cs_error *err)
{
    csi_json_reader r;
    csi_json_init(&r, source, err);
    if (!text) {
        csi_json_fail(&r, CS_ERR_INVALID, "no scenario text");
        return NULL;
    }
    json_t *root = csi_json_parse(&r, text);
    if (!root) return NULL;
    cs_scenario *s = cs_calloc(1, sizeof *s);
    cs_status st = s ? scn_read(&r, root, s) : csi_scn_nomem(&r);
    json_decref(root);
    if (st != CS_OK) cs_scenario_destroy(&s);
    return s;
}

cs_scenario *cs_scenario_load(const char *path, cs_error *err)
{
    if (!path) {
        cs_error_set(err, CS_ERR_INVALID, "no scenario path");
        return NULL;
    }
    char *text = cs_read_file(path, NULL, err);
    if (!text) return NULL;
    cs_scenario *s = cs_scenario_parse(text, path, err);
    cs_free(text);
    return s;
}

static void scn_rod_free(scn_rod *rod)
{
    cs_rod_problem_destroy(&rod->problem);
    cs_rod_destroy(&rod->rod);
    cs_free(rod->name);
    cs_free(rod->edge_section);
    cs_free(rod->section_name);
    cs_free(rod->edge_sec);
    cs_free(rod->rest);
    cs_free(rod->initial);
    cs_free(rod->supports);
    cs_free(rod->forces);
    cs_free(rod->couples);
}

void cs_scenario_destroy(cs_scenario **sp)
{
    if (!sp || !*sp) return;
    cs_scenario *s = *sp;
    for (int64_t i = 0; i < s->nrods; ++i) scn_rod_free(&s->rods[i]);
    for (int64_t i = 0; i < s->nmaterials; ++i) cs_free(s->materials[i].name);
    for (int64_t i = 0; i < s->nsections; ++i) {
        cs_free(s->sections[i].name);
        cs_section_destroy(&s->sections[i].section);
    }
    cs_free(s->rods);
    cs_free(s->views);
    cs_free(s->materials);
    cs_free(s->sections);
    cs_free(s->name);
    cs_free(s);
    *sp = NULL;
}

const cs_scenario_def *cs_scenario_definition(const cs_scenario *s) { return &s->def; }

const char *cs_scenario_name(const cs_scenario *s) { return s->name; }

int64_t cs_scenario_rod_count(const cs_scenario *s) { return s->nrods; }

const cs_scenario_rod *cs_scenario_rod_at(const cs_scenario *s, int64_t i)
{
    return i >= 0 && i < s->nrods ? &s->rods[i].view : NULL;
}

const double *cs_scenario_gravity(const cs_scenario *s) { return s->gravity; }

cs_newton_def cs_scenario_newton_def(const cs_scenario *s) { return s->newton; }
