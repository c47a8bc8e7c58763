/* The picture of a solved rod scenario (see include/cshell/scenario_picture.h). */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/render.h"
#include "cshell/scenario_picture.h"

/* Marker of one support, placed at the deformed position of the vertex it holds. */
static cs_render_marker scn_support_marker(const cs_scenario_support *sup,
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

static int64_t scn_tick_stride(int64_t ne) { return (ne + CS_MAX_TICKS - 1) / CS_MAX_TICKS; }

static int64_t scn_tick_count(int64_t ne)
{
    return (ne + scn_tick_stride(ne) - 1) / scn_tick_stride(ne);
}

/* The scene's arrays: per rod its rest polyline, d1 ticks and deformed polyline; markers. */
typedef struct scn_scene {
    cs_render_scene scene;
    cs_render_polyline *lines;
    cs_render_marker *marks;
    double *ticks; /* 6 per tick: both ends */
    double *rings; /* closed rods: rest and deformed polylines with the first vertex repeated, stress */
    char subtitle[200];
    char tip[64];  /* the largest displacement's label */
} scn_scene;

/* Largest extent of the rest shapes' bounding box: the tick length is a fraction of it. */
static double scn_extent(const cs_scenario_def *s)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int64_t i = 0; i < s->nrods; ++i)
        for (int64_t k = 0; k < s->rods[i].nv; ++k)
            for (int c = 0; c < 3; ++c) {
                lo[c] = fmin(lo[c], s->rods[i].rest_points[3 * k + c]);
                hi[c] = fmax(hi[c], s->rods[i].rest_points[3 * k + c]);
            }
    return fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
}

/* Bars of length len centred on edge midpoints along d1; returns the number of polylines. */
static int64_t scn_rod_ticks(const cs_scenario_rod_result *v, double len, double *pts,
                                cs_render_polyline *lines)
{
    int64_t stride = scn_tick_stride(v->ne), n = 0;
    for (int64_t j = 0; j < v->ne; j += stride, ++n) {
        const double *a = v->points + 3 * j, *b = v->points + 3 * (j + 1 < v->nv ? j + 1 : 0);
        const double *d1 = v->frames + 9 * j + 3;
        double *q = pts + 6 * n;
        for (int c = 0; c < 3; ++c) {
            double mid = 0.5 * (a[c] + b[c]);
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
static int64_t scn_scene_lines(const cs_scenario_def *s, const cs_scenario_result *r,
                                  scn_scene *out)
{
    double len = 0.04 * scn_extent(s), *ring = out->rings;
    int64_t n = 0, nt = 0;
    for (int64_t i = 0; i < cs_scenario_result_count(r); ++i) {
        const cs_scenario_rod_result *v = cs_scenario_result_rod(r, i);
        const double *rest_pts = s->rods[i].rest_points, *def_pts = v->points, *vm = v->von_mises;
        int64_t count = v->nv;
        if (v->ne == v->nv) { /* a closed rod, drawn closed: the first vertex again at the end */
            size_t m = 3 * (size_t)v->nv;
            double *a = ring, *b = ring + m + 3, *c = ring + 2 * m + 6;
            memcpy(a, rest_pts, sizeof(double) * m), memcpy(a + m, rest_pts, sizeof(double) * 3);
            memcpy(b, def_pts, sizeof(double) * m), memcpy(b + m, def_pts, sizeof(double) * 3);
            memcpy(c, vm, sizeof(double) * (size_t)v->nv), c[v->nv] = vm[0];
            rest_pts = a, def_pts = b, vm = c, count = v->nv + 1;
            ring += 7 * (size_t)v->nv + 7;
        }
        cs_render_polyline *rest = &out->lines[n++];
        rest->count = count;
        rest->points = rest_pts;
        rest->color[0] = rest->color[1] = rest->color[2] = 0.75;
        rest->width = 2;
        rest->label = "rest shape";
        int64_t k = scn_rod_ticks(v, len, out->ticks + 6 * nt, out->lines + n);
        n += k;
        nt += k;
        cs_render_polyline *def = &out->lines[n++];
        def->count = count;
        def->points = def_pts;
        def->values = vm;
        def->width = 4;
        def->label = "deformed shape";
        out->scene.scalar_max = fmax(out->scene.scalar_max, v->max_von_mises);
    }
    return n;
}

static int64_t scn_scene_marks(const cs_scenario_def *s, const cs_scenario_result *r,
                                  cs_render_marker *marks)
{
    int64_t n = 0;
    for (int64_t i = 0; i < cs_scenario_result_count(r); ++i) {
        const cs_scenario_rod *rod = &s->rods[i];
        const cs_scenario_rod_result *v = cs_scenario_result_rod(r, i);
        for (int64_t k = 0; k < rod->nsupports; ++k)
            marks[n++] = scn_support_marker(&rod->supports[k], v);
        for (int64_t k = 0; k < rod->nforces; ++k, ++n) {
            memset(&marks[n], 0, sizeof marks[n]);
            marks[n].kind = CS_RENDER_MARKER_FORCE;
            memcpy(marks[n].position, v->points + 3 * rod->forces[k].vertex,
                   sizeof marks[n].position);
            memcpy(marks[n].direction, rod->forces[k].value, sizeof marks[n].direction);
        }
    }
    return n;
}

/* A ring at the vertex that moved farthest from its rest position (the tip of a cantilever),
 * labelled with that displacement in mm; false when nothing moved. */
static bool scn_tip_marker(const cs_scenario_def *s, const cs_scenario_result *r, cs_render_marker *m, char *text,
                           size_t size)
{
    double best = 0;
    const double *at = NULL;
    for (int64_t i = 0; i < cs_scenario_result_count(r); ++i) {
        const cs_scenario_rod_result *v = cs_scenario_result_rod(r, i);
        for (int64_t k = 0; k < v->nv; ++k) {
            const double *p = v->points + 3 * k, *q = s->rods[i].rest_points + 3 * k;
            double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
            if (d > best) best = d, at = p;
        }
    }
    if (!at) return false;
    memset(m, 0, sizeof *m);
    m->kind = CS_RENDER_MARKER_POINT;
    memcpy(m->position, at, sizeof m->position);
    snprintf(text, size, "largest displacement %.4g mm", best * 1e3);
    m->text = text;
    return true;
}

static void scn_subtitle(const cs_scenario_def *s, const cs_scenario_result *r, char *out,
                            size_t size)
{
    double vm = 0;
    int iterations = 0;
    int64_t nrods = cs_scenario_result_count(r);
    for (int64_t i = 0; i < nrods; ++i) {
        vm = fmax(vm, cs_scenario_result_rod(r, i)->max_von_mises);
        iterations += cs_scenario_result_rod(r, i)->report.iterations;
    }
    cs_status st = cs_scenario_result_status(r);
    const double *g = s->gravity;
    char gravity[64] = "";
    if (g[0] != 0 || g[1] != 0 || g[2] != 0)
        snprintf(gravity, sizeof gravity, ", gravity (%g, %g, %g) m/s²", g[0], g[1], g[2]);
    snprintf(out, size,
             "%" PRId64 " rod%s, %s after %d Newton iterations%s, max von Mises %.4g MPa%s",
             nrods, nrods == 1 ? "" : "s", st == CS_OK ? "converged" : cs_status_name(st),
             iterations, cs_scenario_result_stable(r) ? "" : " (not stable)", vm * 1e-6, gravity);
}

static void scn_scene_free(scn_scene *sc)
{
    cs_free(sc->lines);
    cs_free(sc->marks);
    cs_free(sc->ticks);
    cs_free(sc->rings);
}

cs_status cs_scenario_picture_png(const cs_scenario_def *s, const cs_scenario_result *r,
                                  const char *path, const cs_render_def *def, cs_error *err)
{
    if (!s || !r || cs_scenario_result_count(r) != s->nrods)
        return cs_error_set(err, CS_ERR_INVALID, "picture needs a scenario and its result");
    int64_t nmarks = 0, nticks = 0, nring = 1;
    for (int64_t i = 0; i < s->nrods; ++i) {
        nmarks += s->rods[i].nsupports + s->rods[i].nforces;
        nticks += scn_tick_count(s->rods[i].ne);
        if (s->rods[i].closed) nring += 7 * s->rods[i].nv + 7;
    }
    scn_scene sc;
    memset(&sc, 0, sizeof sc);
    sc.lines = cs_calloc((size_t)(2 * cs_scenario_result_count(r) + nticks), sizeof *sc.lines);
    sc.marks = cs_calloc((size_t)(nmarks + 1), sizeof *sc.marks);
    sc.ticks = cs_malloc(sizeof(double) * 6 * (size_t)nticks);
    sc.rings = cs_malloc(sizeof(double) * (size_t)nring);
    if (!sc.lines || !sc.marks || !sc.ticks || !sc.rings) {
        scn_scene_free(&sc);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory drawing the picture");
    }
    sc.scene.npolylines = scn_scene_lines(s, r, &sc);
    sc.scene.polylines = sc.lines;
    sc.scene.nmarkers = scn_scene_marks(s, r, sc.marks);
    if (scn_tip_marker(s, r, &sc.marks[sc.scene.nmarkers], sc.tip, sizeof sc.tip)) ++sc.scene.nmarkers;
    sc.scene.dimensions = true; /* scale bar and extents, as the deploy pictures */
    sc.scene.markers = sc.marks;
    scn_subtitle(s, r, sc.subtitle, sizeof sc.subtitle);
    sc.scene.title = s->name;
    sc.scene.subtitle = sc.subtitle;
    sc.scene.scalar_label = "von Mises stress (MPa)";
    sc.scene.scalar_unit = 1e6;
    sc.scene.scalar_min = 0; /* stress magnitude: the colour scale starts at zero */
    cs_status st = cs_render_polylines_png(path, &sc.scene, def, err);
    scn_scene_free(&sc);
    return st;
}
