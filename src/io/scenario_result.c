/* Solving a loaded scenario, the "cshell.result/1" file and the scenario picture
 * (see include/cshell/scenario.h and docs/formats.md). */
#include <inttypes.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/render.h"
#include "io/scenario_internal.h"

#define CS_RESULT_FORMAT "cshell.result/1"

/* A solved rod with the storage behind its public view. */
typedef struct cs_scn_rod_result {
    cs_scenario_rod_result view;
    char *name;
    double *points, *theta, *frames, *von_mises;
    cs_scenario_reaction *reactions;
} cs_scn_rod_result;

struct cs_scenario_result {
    char *scenario;
    int64_t nrods;
    cs_scn_rod_result *rods;
};

cs_scenario_solve_def cs_scenario_solve_def_default(void)
{
    cs_scenario_solve_def d;
    d.max_iterations = 0;
    d.tolerance = 0;
    d.verbose = false;
    d.progress = NULL;
    d.progress_ctx = NULL;
    return d;
}

/* ---------------------------------------------------------------------------------- */
/* Stresses (thesis Appendix A.3) */

/* von Mises stress of strain e on the section of edge j, for the edge's section scale s:
 * coordinates on the section scale with s, so curvature and twist act as if multiplied by s. */
static double cs_scn_edge_stress(const cs_scenario *s, const cs_scn_rod *rod, const double *p,
                                 int64_t j, const cs_section_strain *e)
{
    int64_t ne = rod->view.nv - 1, ni = ne - 1;
    double scale = p[ne + 3 * ni + j];
    cs_section_strain scaled = *e;
    scaled.kappa[0] *= scale;
    scaled.kappa[1] *= scale;
    scaled.twist *= scale;
    const cs_scn_material *m = &s->materials[rod->material];
    return cs_section_max_von_mises(s->sections[rod->edge_section[j]].section, m->E, m->G, &scaled);
}

/* Axial strain l/l̄ - 1 of edge j at x. */
static double cs_scn_edge_strain(const double *x, const double *p, int64_t j)
{
    const double *a = x + 3 * j, *b = a + 3;
    return hypot(hypot(b[0] - a[0], b[1] - a[1]), b[2] - a[2]) / p[j] - 1;
}

/* Per-vertex von Mises stress: at interior vertices from the axial strain (mean of the two
 * edges), curvature (κ - κ̄)/ℓ̄ and twist rate (m - m̄)/ℓ̄, the larger of the two adjacent
 * sections; at the two ends, where no curvature is defined, from the end edge's axial strain. */
static void cs_scn_vertex_stresses(const cs_scenario *s, const cs_scn_rod *rod, const double *x,
                                   const double *p, double *vm)
{
    int64_t nv = rod->view.nv, ne = nv - 1, ni = nv - 2;
    const double *kbar = p + ne, *mbar = p + ne + 2 * ni;
    for (int64_t end = 0; end < 2; ++end) {
        int64_t j = end ? ne - 1 : 0;
        cs_section_strain e = {cs_scn_edge_strain(x, p, j), {0, 0}, 0};
        vm[end ? nv - 1 : 0] = cs_scn_edge_stress(s, rod, p, j, &e);
    }
    for (int64_t i = 1; i <= ni; ++i) {
        double kappa[2], m = 0, lv = 0.5 * (p[i - 1] + p[i]);
        cs_rod_vertex_strain(rod->rod, x, i, kappa, &m);
        cs_section_strain e;
        e.axial = 0.5 * (cs_scn_edge_strain(x, p, i - 1) + cs_scn_edge_strain(x, p, i));
        e.kappa[0] = (kappa[0] - kbar[2 * (i - 1)]) / lv;
        e.kappa[1] = (kappa[1] - kbar[2 * (i - 1) + 1]) / lv;
        e.twist = (m - mbar[i - 1]) / lv;
        vm[i] =
            fmax(cs_scn_edge_stress(s, rod, p, i - 1, &e), cs_scn_edge_stress(s, rod, p, i, &e));
    }
}

/* ---------------------------------------------------------------------------------- */
/* Collecting one rod's result */

static void cs_scn_result_rod_free(cs_scn_rod_result *rr)
{
    free(rr->name);
    free(rr->points);
    free(rr->theta);
    free(rr->frames);
    free(rr->von_mises);
    free(rr->reactions);
}

/* Reactions: one force per vertex with a fixed component, one torque per fixed edge angle. */
static cs_status cs_scn_collect_reactions(const cs_scn_rod *rod, const double *x,
                                          cs_scn_rod_result *rr, cs_error *err)
{
    int64_t nv = rod->view.nv, ne = nv - 1, nvars = 3 * nv + ne;
    const bool *fixed = cs_rod_problem_fixed(rod->problem);
    double *r = malloc(sizeof(double) * (size_t)nvars);
    rr->reactions = calloc((size_t)(nv + ne), sizeof *rr->reactions);
    if (!r || !rr->reactions) {
        free(r);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory collecting reactions");
    }
    cs_rod_problem_reactions(rod->problem, x, r);
    int64_t n = 0;
    for (int64_t v = 0; v < nv; ++v) {
        if (!fixed[3 * v] && !fixed[3 * v + 1] && !fixed[3 * v + 2]) continue;
        cs_scenario_reaction *re = &rr->reactions[n++];
        re->index = v;
        memcpy(re->value, r + 3 * v, sizeof re->value);
    }
    for (int64_t j = 0; j < ne; ++j) {
        if (!fixed[3 * nv + j]) continue;
        cs_scenario_reaction *re = &rr->reactions[n++];
        re->is_torque = true;
        re->index = j;
        re->value[0] = r[3 * nv + j];
    }
    free(r);
    rr->view.nreactions = n;
    return CS_OK;
}

static cs_status cs_scn_collect_fields(const cs_scenario *s, const cs_scn_rod *rod, const double *x,
                                       cs_scn_rod_result *rr, cs_error *err)
{
    int64_t nv = rod->view.nv, ne = nv - 1;
    int64_t np = cs_rod_nparams(rod->rod);
    double *p = malloc(sizeof(double) * (size_t)np);
    rr->points = malloc(sizeof(double) * 3 * (size_t)nv);
    rr->theta = malloc(sizeof(double) * (size_t)ne);
    rr->frames = malloc(sizeof(double) * 9 * (size_t)ne);
    rr->von_mises = malloc(sizeof(double) * (size_t)nv);
    if (!p || !rr->points || !rr->theta || !rr->frames || !rr->von_mises) {
        free(p);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory collecting results");
    }
    memcpy(rr->points, x, sizeof(double) * 3 * (size_t)nv);
    memcpy(rr->theta, x + 3 * nv, sizeof(double) * (size_t)ne);
    for (int64_t j = 0; j < ne; ++j) {
        double *f = rr->frames + 9 * j;
        cs_rod_material_frame(rod->rod, x, j, f, f + 3, f + 6);
    }
    cs_rod_params_get(rod->rod, p);
    cs_scn_vertex_stresses(s, rod, x, p, rr->von_mises);
    free(p);
    rr->view.max_von_mises = 0;
    for (int64_t i = 0; i < nv; ++i)
        rr->view.max_von_mises = fmax(rr->view.max_von_mises, rr->von_mises[i]);
    return CS_OK;
}

static cs_status cs_scn_collect(const cs_scenario *s, const cs_scn_rod *rod, const double *x,
                                const cs_newton_report *report, cs_scn_rod_result *rr,
                                cs_error *err)
{
    rr->name = malloc(strlen(rod->name) + 1);
    if (!rr->name) return cs_error_set(err, CS_ERR_NOMEM, "out of memory collecting results");
    strcpy(rr->name, rod->name);
    cs_status st = cs_scn_collect_fields(s, rod, x, rr, err);
    if (st == CS_OK) st = cs_scn_collect_reactions(rod, x, rr, err);
    if (st != CS_OK) return st;
    cs_scenario_rod_result *v = &rr->view;
    v->name = rr->name;
    v->report = *report;
    v->nv = rod->view.nv;
    v->ne = rod->view.nv - 1;
    double elastic = cs_rod_energy(rod->rod, x, &v->energy);
    v->external_energy = cs_rod_problem_load_energy(rod->problem, x);
    v->total_energy = elastic + v->external_energy;
    v->points = rr->points;
    v->theta = rr->theta;
    v->frames = rr->frames;
    v->von_mises = rr->von_mises;
    v->reactions = rr->reactions;
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* Solving */

static cs_newton_def cs_scn_solver_options(const cs_scenario *s, const cs_scenario_solve_def *def)
{
    cs_newton_def nd = s->newton;
    if (def->max_iterations > 0) nd.max_iter = def->max_iterations;
    if (def->tolerance > 0) nd.gtol_rel = def->tolerance;
    nd.verbose = nd.verbose || def->verbose;
    return nd;
}

/* Solve one rod from its initial state and collect its result. */
static cs_status cs_scn_solve_rod(const cs_scenario *s, cs_scn_rod *rod, const cs_newton_def *nd,
                                  cs_scn_rod_result *rr, cs_error *err)
{
    int64_t nvars = cs_rod_nvars(rod->rod);
    double *x = malloc(sizeof(double) * (size_t)nvars);
    if (!x) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    memcpy(x, rod->initial, sizeof(double) * (size_t)nvars);
    cs_newton *newton = NULL;
    cs_newton_report report;
    memset(&report, 0, sizeof report);
    cs_status st = cs_rod_set_state(rod->rod, x, err); /* a solve always starts afresh */
    if (st == CS_OK) {
        cs_model model = cs_rod_problem_model(rod->problem);
        newton = cs_newton_create(&model, cs_rod_problem_fixed(rod->problem), nd, err);
        st = newton ? cs_newton_solve(newton, x, &report, err) : (err ? err->status : CS_ERR_NOMEM);
    }
    cs_newton_destroy(&newton);
    if (st >= CS_OK) st = cs_scn_collect(s, rod, x, &report, rr, err);
    free(x);
    return st;
}

cs_scenario_result *cs_scenario_solve(cs_scenario *s, const cs_scenario_solve_def *def,
                                      cs_error *err)
{
    if (!s) {
        cs_error_set(err, CS_ERR_INVALID, "no scenario to solve");
        return NULL;
    }
    cs_scenario_solve_def d = def ? *def : cs_scenario_solve_def_default();
    cs_newton_def nd = cs_scn_solver_options(s, &d);
    cs_scenario_result *r = calloc(1, sizeof *r);
    if (r) r->rods = calloc((size_t)s->nrods, sizeof *r->rods);
    if (r && r->rods) r->scenario = malloc(strlen(s->name) + 1);
    if (!r || !r->rods || !r->scenario) {
        cs_scenario_result_destroy(&r);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    strcpy(r->scenario, s->name);
    for (int64_t i = 0; i < s->nrods; ++i) {
        r->nrods = i + 1;
        cs_error e;
        cs_error_clear(&e);
        if (cs_scn_solve_rod(s, &s->rods[i], &nd, &r->rods[i], &e) < CS_OK) {
            cs_error_set(err, e.status, "rod '%s': %s", s->rods[i].name, e.message);
            cs_scenario_result_destroy(&r);
            return NULL;
        }
        if (d.progress) d.progress(d.progress_ctx, &r->rods[i].view);
    }
    return r;
}

void cs_scenario_result_destroy(cs_scenario_result **rp)
{
    if (!rp || !*rp) return;
    cs_scenario_result *r = *rp;
    for (int64_t i = 0; r->rods && i < r->nrods; ++i) cs_scn_result_rod_free(&r->rods[i]);
    free(r->rods);
    free(r->scenario);
    free(r);
    *rp = NULL;
}

int64_t cs_scenario_result_count(const cs_scenario_result *r) { return r->nrods; }

const cs_scenario_rod_result *cs_scenario_result_rod(const cs_scenario_result *r, int64_t i)
{
    return i >= 0 && i < r->nrods ? &r->rods[i].view : NULL;
}

cs_status cs_scenario_result_status(const cs_scenario_result *r)
{
    for (int64_t i = 0; i < r->nrods; ++i)
        if (r->rods[i].view.report.status != CS_OK) return r->rods[i].view.report.status;
    return CS_OK;
}

bool cs_scenario_result_stable(const cs_scenario_result *r)
{
    for (int64_t i = 0; i < r->nrods; ++i)
        if (!r->rods[i].view.report.stable) return false;
    return true;
}

/* ---------------------------------------------------------------------------------- */
/* Result file */

/* JSON builders: each returns NULL when out of memory (jansson then ignores the value,
 * and the final check on the whole tree reports it). */
static json_t *cs_jnum(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *cs_jvec(const double *v, size_t n)
{
    json_t *a = json_array();
    for (size_t i = 0; a && i < n; ++i)
        if (json_array_append_new(a, cs_jnum(v[i])) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

/* Array of count vectors of dim numbers each. */
static json_t *cs_jvecs(const double *v, int64_t count, size_t dim)
{
    json_t *a = json_array();
    for (int64_t i = 0; a && i < count; ++i)
        if (json_array_append_new(a, cs_jvec(v + (size_t)i * dim, dim)) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

/* Set key to value in obj; false (and value released) on failure. */
static bool cs_jset(json_t *obj, const char *key, json_t *value)
{
    return json_object_set_new(obj, key, value) == 0;
}

static json_t *cs_json_energy(const cs_scenario_rod_result *v)
{
    json_t *o = json_object();
    bool ok = cs_jset(o, "stretch", cs_jnum(v->energy.stretch));
    ok = ok && cs_jset(o, "bend", cs_jnum(v->energy.bend));
    ok = ok && cs_jset(o, "twist", cs_jnum(v->energy.twist));
    ok = ok && cs_jset(o, "external", cs_jnum(v->external_energy));
    ok = ok && cs_jset(o, "total", cs_jnum(v->total_energy));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

static json_t *cs_json_frame(const cs_scenario_rod_result *v, int64_t j)
{
    const double *f = v->frames + 9 * j;
    json_t *o = json_object();
    bool ok = cs_jset(o, "t", cs_jvec(f, 3)) && cs_jset(o, "d1", cs_jvec(f + 3, 3)) &&
              cs_jset(o, "d2", cs_jvec(f + 6, 3));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

static json_t *cs_json_reaction(const cs_scenario_rod_result *v, int64_t k)
{
    const cs_scenario_reaction *re = &v->reactions[k];
    json_t *o = json_object();
    bool ok = re->is_torque ? cs_jset(o, "edge", json_integer(re->index)) &&
                                  cs_jset(o, "torque", cs_jnum(re->value[0]))
                            : cs_jset(o, "vertex", json_integer(re->index)) &&
                                  cs_jset(o, "force", cs_jvec(re->value, 3));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

/* Array of n entries item(v, k). */
static json_t *cs_json_list(const cs_scenario_rod_result *v, int64_t n,
                            json_t *(*item)(const cs_scenario_rod_result *v, int64_t k))
{
    json_t *a = json_array();
    for (int64_t k = 0; a && k < n; ++k)
        if (json_array_append_new(a, item(v, k)) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

static json_t *cs_json_rod(const cs_scenario_rod_result *v)
{
    json_t *o = json_object();
    bool ok = cs_jset(o, "name", json_string(v->name));
    ok = ok && cs_jset(o, "status", json_string(cs_status_name(v->report.status)));
    ok = ok && cs_jset(o, "iterations", json_integer(v->report.iterations));
    ok = ok && cs_jset(o, "stable", json_boolean(v->report.stable));
    ok = ok && cs_jset(o, "gradient_norm", cs_jnum(v->report.grad_norm));
    ok = ok && cs_jset(o, "energy", cs_json_energy(v));
    ok = ok && cs_jset(o, "max_von_mises", cs_jnum(v->max_von_mises));
    ok = ok && cs_jset(o, "points", cs_jvecs(v->points, v->nv, 3));
    ok = ok && cs_jset(o, "theta", cs_jvec(v->theta, (size_t)v->ne));
    ok = ok && cs_jset(o, "frames", cs_json_list(v, v->ne, cs_json_frame));
    ok = ok && cs_jset(o, "von_mises", cs_jvec(v->von_mises, (size_t)v->nv));
    ok = ok && cs_jset(o, "reactions", cs_json_list(v, v->nreactions, cs_json_reaction));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

static json_t *cs_json_result(const cs_scenario_result *r)
{
    char generator[64];
    snprintf(generator, sizeof generator, "cshell %s", cs_version());
    json_t *root = json_object();
    bool ok = cs_jset(root, "format", json_string(CS_RESULT_FORMAT));
    ok = ok && cs_jset(root, "generator", json_string(generator));
    ok = ok && cs_jset(root, "scenario", json_string(r->scenario));
    ok = ok && cs_jset(root, "rods", json_array());
    json_t *rods = json_object_get(root, "rods");
    for (int64_t i = 0; ok && i < r->nrods; ++i)
        ok = json_array_append_new(rods, cs_json_rod(&r->rods[i].view)) == 0;
    if (!ok) json_decref(root);
    return ok ? root : NULL;
}

char *cs_scenario_result_json(const cs_scenario_result *r, cs_error *err)
{
    if (!r) {
        cs_error_set(err, CS_ERR_INVALID, "no result");
        return NULL;
    }
    json_t *root = cs_json_result(r);
    char *text = root ? json_dumps(root, JSON_INDENT(2) | JSON_REAL_PRECISION(17)) : NULL;
    json_decref(root);
    if (!text) cs_error_set(err, CS_ERR_NOMEM, "out of memory writing the result");
    return text;
}

cs_status cs_scenario_result_write(const cs_scenario_result *r, const char *path, cs_error *err)
{
    char *text = cs_scenario_result_json(r, err);
    if (!text) return err ? err->status : CS_ERR_NOMEM;
    size_t n = strlen(text);
    text[n] = '\n'; /* end the file with a newline (replaces the terminator, size passed) */
    cs_status st = cs_write_file_atomic(path, text, n + 1, err);
    free(text);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* Picture */

/* Marker of one support, placed at the deformed position of the vertex it holds. */
static cs_render_marker cs_scn_support_marker(const cs_scenario_support *sup,
                                              const cs_scenario_rod_result *v)
{
    static const cs_render_marker_kind kinds[] = {CS_RENDER_MARKER_CLAMP, CS_RENDER_MARKER_PIN,
                                                  CS_RENDER_MARKER_DISPLACEMENT,
                                                  CS_RENDER_MARKER_TWIST};
    cs_render_marker m;
    memset(&m, 0, sizeof m);
    m.kind = kinds[sup->kind];
    bool at_end = sup->kind == CS_SUPPORT_CLAMP || sup->kind == CS_SUPPORT_TWIST;
    int64_t vertex = at_end ? (sup->end ? v->nv - 1 : 0) : sup->vertex;
    memcpy(m.position, v->points + 3 * vertex, sizeof m.position);
    return m;
}

/* Ticks across the deformed rods along d1 show how the sections turn (twist); at most
 * CS_MAX_TICKS per rod. */
#define CS_MAX_TICKS 60

static int64_t cs_scn_tick_stride(int64_t ne) { return (ne + CS_MAX_TICKS - 1) / CS_MAX_TICKS; }

static int64_t cs_scn_tick_count(int64_t ne)
{
    return (ne + cs_scn_tick_stride(ne) - 1) / cs_scn_tick_stride(ne);
}

/* The scene's arrays: per rod its rest polyline, d1 ticks and deformed polyline; markers. */
typedef struct cs_scn_scene {
    cs_render_scene scene;
    cs_render_polyline *lines;
    cs_render_marker *marks;
    double *ticks; /* 6 per tick: both ends */
    char subtitle[200];
} cs_scn_scene;

/* Largest extent of the rest shapes' bounding box: the tick length is a fraction of it. */
static double cs_scn_extent(const cs_scenario *s)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t i = 0; i < s->nrods; ++i)
        for (int64_t k = 0; k < s->rods[i].view.nv; ++k)
            for (int c = 0; c < 3; ++c) {
                lo[c] = fmin(lo[c], s->rods[i].rest[3 * k + c]);
                hi[c] = fmax(hi[c], s->rods[i].rest[3 * k + c]);
            }
    return fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
}

/* Bars of length len centred on edge midpoints along d1; returns the number of polylines. */
static int64_t cs_scn_rod_ticks(const cs_scenario_rod_result *v, double len, double *pts,
                                cs_render_polyline *lines)
{
    int64_t stride = cs_scn_tick_stride(v->ne), n = 0;
    for (int64_t j = 0; j < v->ne; j += stride, ++n) {
        const double *a = v->points + 3 * j, *d1 = v->frames + 9 * j + 3;
        double *q = pts + 6 * n;
        for (int c = 0; c < 3; ++c) {
            double mid = 0.5 * (a[c] + a[c + 3]);
            q[c] = mid - 0.5 * len * d1[c];
            q[c + 3] = mid + 0.5 * len * d1[c];
        }
        cs_render_polyline *t = &lines[n];
        t->count = 2;
        t->points = q;
        t->color[0] = t->color[1] = t->color[2] = 0.35;
        t->width = 1.2;
        t->label = "section orientation (d1)";
    }
    return n;
}

/* All polylines, in drawing order; returns their number. */
static int64_t cs_scn_scene_lines(const cs_scenario *s, const cs_scenario_result *r,
                                  cs_scn_scene *out)
{
    double len = 0.04 * cs_scn_extent(s);
    int64_t n = 0, nt = 0;
    for (int64_t i = 0; i < r->nrods; ++i) {
        const cs_scenario_rod_result *v = &r->rods[i].view;
        cs_render_polyline *rest = &out->lines[n++];
        rest->count = v->nv;
        rest->points = s->rods[i].rest;
        rest->color[0] = rest->color[1] = rest->color[2] = 0.75;
        rest->width = 2;
        rest->label = "rest shape";
        int64_t k = cs_scn_rod_ticks(v, len, out->ticks + 6 * nt, out->lines + n);
        n += k;
        nt += k;
        cs_render_polyline *def = &out->lines[n++];
        def->count = v->nv;
        def->points = v->points;
        def->values = v->von_mises;
        def->width = 4;
        def->label = "deformed shape";
        out->scene.scalar_max = fmax(out->scene.scalar_max, v->max_von_mises);
    }
    return n;
}

static int64_t cs_scn_scene_marks(const cs_scenario *s, const cs_scenario_result *r,
                                  cs_render_marker *marks)
{
    int64_t n = 0;
    for (int64_t i = 0; i < r->nrods; ++i) {
        const cs_scn_rod *rod = &s->rods[i];
        const cs_scenario_rod_result *v = &r->rods[i].view;
        for (int64_t k = 0; k < rod->view.nsupports; ++k)
            marks[n++] = cs_scn_support_marker(&rod->supports[k], v);
        for (int64_t k = 0; k < rod->view.nforces; ++k, ++n) {
            memset(&marks[n], 0, sizeof marks[n]);
            marks[n].kind = CS_RENDER_MARKER_FORCE;
            memcpy(marks[n].position, v->points + 3 * rod->forces[k].vertex,
                   sizeof marks[n].position);
            memcpy(marks[n].direction, rod->forces[k].value, sizeof marks[n].direction);
        }
    }
    return n;
}

static void cs_scn_subtitle(const cs_scenario *s, const cs_scenario_result *r, char *out,
                            size_t size)
{
    double vm = 0;
    int iterations = 0;
    for (int64_t i = 0; i < r->nrods; ++i) {
        vm = fmax(vm, r->rods[i].view.max_von_mises);
        iterations += r->rods[i].view.report.iterations;
    }
    cs_status st = cs_scenario_result_status(r);
    const double *g = s->gravity;
    char gravity[64] = "";
    if (g[0] != 0 || g[1] != 0 || g[2] != 0)
        snprintf(gravity, sizeof gravity, ", gravity (%g, %g, %g) m/s²", g[0], g[1], g[2]);
    snprintf(out, size,
             "%" PRId64 " rod%s, %s after %d Newton iterations%s, max von Mises %.4g MPa%s",
             r->nrods, r->nrods == 1 ? "" : "s", st == CS_OK ? "converged" : cs_status_name(st),
             iterations, cs_scenario_result_stable(r) ? "" : " (not stable)", vm * 1e-6, gravity);
}

static void cs_scn_scene_free(cs_scn_scene *sc)
{
    free(sc->lines);
    free(sc->marks);
    free(sc->ticks);
}

cs_status cs_scenario_picture_png(const cs_scenario *s, const cs_scenario_result *r,
                                  const char *path, const cs_render_def *def, cs_error *err)
{
    if (!s || !r || r->nrods != s->nrods)
        return cs_error_set(err, CS_ERR_INVALID, "picture needs a scenario and its result");
    int64_t nmarks = 0, nticks = 0;
    for (int64_t i = 0; i < s->nrods; ++i) {
        nmarks += s->rods[i].view.nsupports + s->rods[i].view.nforces;
        nticks += cs_scn_tick_count(s->rods[i].view.nv - 1);
    }
    cs_scn_scene sc;
    memset(&sc, 0, sizeof sc);
    sc.lines = calloc((size_t)(2 * r->nrods + nticks), sizeof *sc.lines);
    sc.marks = calloc((size_t)(nmarks ? nmarks : 1), sizeof *sc.marks);
    sc.ticks = malloc(sizeof(double) * 6 * (size_t)nticks);
    if (!sc.lines || !sc.marks || !sc.ticks) {
        cs_scn_scene_free(&sc);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory drawing the picture");
    }
    sc.scene.npolylines = cs_scn_scene_lines(s, r, &sc);
    sc.scene.polylines = sc.lines;
    sc.scene.nmarkers = cs_scn_scene_marks(s, r, sc.marks);
    sc.scene.markers = sc.marks;
    cs_scn_subtitle(s, r, sc.subtitle, sizeof sc.subtitle);
    sc.scene.title = s->name;
    sc.scene.subtitle = sc.subtitle;
    sc.scene.scalar_label = "von Mises stress (MPa)";
    sc.scene.scalar_unit = 1e6;
    sc.scene.scalar_min = 0; /* stress magnitude: the colour scale starts at zero */
    cs_status st = cs_render_polylines_png(path, &sc.scene, def, err);
    cs_scn_scene_free(&sc);
    return st;
}
