/* The "cshell.result/1" file of a solved scenario (see include/cshell/scenario_format.h and
 * docs/formats.md). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/scenario_format.h"
#include "io/json_read.h"

#define CS_RESULT_FORMAT "cshell.result/1"

/* ---------------------------------------------------------------------------------- */
/* Result file */

/* JSON builders: each returns NULL when out of memory (jansson then ignores the value,
 * and the final check on the whole tree reports it). */
static json_t *jnum(double v) { return isfinite(v) ? json_real(v) : json_null(); }

static json_t *jvec(const double *v, size_t n)
{
    json_t *a = json_array();
    for (size_t i = 0; a && i < n; ++i)
        if (json_array_append_new(a, jnum(v[i])) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

/* Array of count vectors of dim numbers each. */
static json_t *jvecs(const double *v, int64_t count, size_t dim)
{
    json_t *a = json_array();
    for (int64_t i = 0; a && i < count; ++i)
        if (json_array_append_new(a, jvec(v + (size_t)i * dim, dim)) != 0) {
            json_decref(a);
            return NULL;
        }
    return a;
}

/* Set key to value in obj; false (and value released) on failure. */
static bool jset(json_t *obj, const char *key, json_t *value)
{
    return json_object_set_new(obj, key, value) == 0;
}

static json_t *json_energy(const cs_scenario_rod_result *v)
{
    json_t *o = json_object();
    bool ok = jset(o, "stretch", jnum(v->energy.stretch));
    ok = ok && jset(o, "bend", jnum(v->energy.bend));
    ok = ok && jset(o, "twist", jnum(v->energy.twist));
    ok = ok && jset(o, "external", jnum(v->external_energy));
    ok = ok && jset(o, "total", jnum(v->total_energy));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

static json_t *json_frame(const cs_scenario_rod_result *v, int64_t j)
{
    const double *f = v->frames + 9 * j;
    json_t *o = json_object();
    bool ok = jset(o, "t", jvec(f, 3)) && jset(o, "d1", jvec(f + 3, 3)) &&
              jset(o, "d2", jvec(f + 6, 3));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

static json_t *json_reaction(const cs_scenario_rod_result *v, int64_t k)
{
    const cs_scenario_reaction *re = &v->reactions[k];
    json_t *o = json_object();
    bool ok = re->is_torque ? jset(o, "edge", json_integer(re->index)) &&
                                  jset(o, "torque", jnum(re->value[0]))
                            : jset(o, "vertex", json_integer(re->index)) &&
                                  jset(o, "force", jvec(re->value, 3));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

/* Array of n entries item(v, k). */
static json_t *json_list(const cs_scenario_rod_result *v, int64_t n,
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

static json_t *json_rod(const cs_scenario_rod_result *v)
{
    json_t *o = json_object();
    bool ok = jset(o, "name", json_string(v->name));
    ok = ok && jset(o, "status", json_string(cs_status_name(v->report.status)));
    ok = ok && jset(o, "iterations", json_integer(v->report.iterations));
    ok = ok && jset(o, "stable", json_boolean(v->report.stable));
    if (v->ne == v->nv) ok = ok && jset(o, "closed", json_true()); /* written for rings only */
    ok = ok && jset(o, "gradient_norm", jnum(v->report.grad_norm));
    ok = ok && jset(o, "energy", json_energy(v));
    ok = ok && jset(o, "max_von_mises", jnum(v->max_von_mises));
    ok = ok && jset(o, "points", jvecs(v->points, v->nv, 3));
    ok = ok && jset(o, "theta", jvec(v->theta, (size_t)v->ne));
    ok = ok && jset(o, "frames", json_list(v, v->ne, json_frame));
    ok = ok && jset(o, "von_mises", jvec(v->von_mises, (size_t)v->nv));
    ok = ok && jset(o, "reactions", json_list(v, v->nreactions, json_reaction));
    if (!ok) json_decref(o);
    return ok ? o : NULL;
}

static json_t *json_result(const cs_scenario_result *r)
{
    char generator[64];
    snprintf(generator, sizeof generator, "cshell %s", cs_version());
    json_t *root = json_object();
    bool ok = jset(root, "format", json_string(CS_RESULT_FORMAT));
    ok = ok && jset(root, "generator", json_string(generator));
    ok = ok && jset(root, "scenario", json_string(cs_scenario_result_name(r)));
    ok = ok && jset(root, "rods", json_array());
    json_t *rods = json_object_get(root, "rods");
    for (int64_t i = 0; ok && i < cs_scenario_result_count(r); ++i)
        ok = json_array_append_new(rods, json_rod(cs_scenario_result_rod(r, i))) == 0;
    if (!ok) json_decref(root);
    return ok ? root : NULL;
}

char *cs_scenario_result_json(const cs_scenario_result *r, cs_error *err)
{
    csi_json_use_allocator();
    if (!r) {
        cs_error_set(err, CS_ERR_INVALID, "no result");
        return NULL;
    }
    json_t *root = json_result(r);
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
    cs_free(text);
    return st;
}
