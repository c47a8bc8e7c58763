/* Reading of "cshell.design/1" files into a design, its variables and edge properties, and
 * their flat linkage as a linkage file (design notes in include/cshell/design_format.h).
 * The cut files of a design's flat beams: src/fab/cut.c. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/design_format.h"
#include "cshell/io.h"
#include "geom/graph.h"
#include "io/design_format_internal.h"
#include "io/material_section.h"

/* A loaded design file. */
struct cs_design_file {
    char *name;
    char *source;  /* file name for messages */
    json_t *root;  /* the parsed file, for writing it back with new variables (cs_design_file_format_q) */
    json_t *extra; /* the linkage-format keys: name, description, materials, sections, material,
                      section, deployment, actuation (as joints), pin_joint */
    int64_t nmaterials, nsections;
    csi_scn_material *materials;
    csi_scn_section *sections;
    int64_t material, section; /* the beams' */
    cs_rod_edge_props props;
    double width, thickness; /* section extents along u and v (m) */
    int64_t nnodes;
    double *nodes; /* 2 nnodes */
    int64_t ncurves;
    cs_design_curve *curves;
    int64_t **curve_nodes;
    int *family; /* ncurves: 0 or 1 */
    int64_t k;
    double spacing;    /* median node spacing (m): the scale of the geometry bounds */
    cs_design_def def; /* curves point into curves */
    cs_design *design;
    double *q;
    double *weights; /* nnodes target weights (all 1 when the file has none) */
    bool *boundary;  /* nnodes: the first or last joint along one of its curves */
    cs_design_symmetry *symmetry; /* "symmetry", NULL when the file has none */
};

/* ---------------------------------------------------------------------------------- */
/* Lifetime and accessors */

void cs_design_file_destroy(cs_design_file **fp)
{
    if (!fp || !*fp) return;
    cs_design_file *f = *fp;
    for (int64_t i = 0; i < f->nmaterials; ++i) cs_free(f->materials[i].name);
    for (int64_t i = 0; i < f->nsections; ++i) {
        cs_free(f->sections[i].name);
        cs_section_destroy(&f->sections[i].section);
    }
    cs_free(f->materials), cs_free(f->sections);
    if (f->extra) json_decref(f->extra);
    if (f->root) json_decref(f->root);
    for (int64_t c = 0; c < f->ncurves; ++c) cs_free(f->curve_nodes ? f->curve_nodes[c] : NULL);
    cs_free(f->curve_nodes), cs_free(f->curves), cs_free(f->nodes), cs_free(f->q), cs_free(f->family);
    cs_free(f->weights), cs_free(f->boundary);
    cs_free(f->name), cs_free(f->source);
    cs_design_symmetry_destroy(&f->symmetry);
    cs_design_destroy(&f->design);
    cs_free(f);
    *fp = NULL;
}

cs_design *cs_design_file_design(const cs_design_file *f) { return f->design; }
const double *cs_design_file_q(const cs_design_file *f) { return f->q; }
cs_rod_edge_props cs_design_file_props(const cs_design_file *f) { return f->props; }
const char *cs_design_file_name(const cs_design_file *f) { return f->name ? f->name : ""; }
int cs_design_file_family(const cs_design_file *f, int64_t curve)
{
    return curve >= 0 && curve < f->ncurves ? f->family[curve] : -1;
}
const int *cs_design_file_families(const cs_design_file *f) { return f->family; }
const cs_design_def *cs_design_file_def(const cs_design_file *f) { return &f->def; }
double cs_design_file_beam_width(const cs_design_file *f) { return f->width; }
double cs_design_file_beam_thickness(const cs_design_file *f) { return f->thickness; }
const json_t *csi_design_file_json(const cs_design_file *f) { return f->root; }
const char *csi_design_file_source(const cs_design_file *f) { return f->source ? f->source : "<design>"; }
const double *cs_design_file_target_weights(const cs_design_file *f) { return f->weights; }
bool cs_design_file_boundary_node(const cs_design_file *f, int64_t node)
{
    return node >= 0 && node < f->nnodes && f->boundary[node];
}
const cs_design_symmetry *cs_design_file_symmetry(const cs_design_file *f) { return f->symmetry; }
double cs_design_file_yield_stress(const cs_design_file *f)
{
    double y = f->materials[f->material].yield_stress;
    return y > 0 ? y : NAN;
}

/* ---------------------------------------------------------------------------------- */
/* Reading */

static cs_status df_read_ref(csi_json_reader *r, const json_t *root, const char *key, const cs_design_file *f,
                                bool section, int64_t *out)
{
    const json_t *v = json_object_get(root, key);
    if (!v) return csi_json_fail_key(r, key, CS_ERR_PARSE, "required field is missing");
    size_t mark = csi_json_push_key(r, key);
    cs_status st = section ? csi_scn_read_ref(r, v, f->sections, sizeof *f->sections, f->nsections, "section", out)
                           : csi_scn_read_ref(r, v, f->materials, sizeof *f->materials, f->nmaterials, "material", out);
    csi_json_pop(r, mark);
    return st;
}

/* An integer array element e naming a node; *out its index. */
static cs_status df_node_index(csi_json_reader *r, const json_t *e, const cs_design_file *f, int64_t *out)
{
    if (!json_is_integer(e))
        return csi_json_fail(r, CS_ERR_PARSE, "expected a node index (an integer), got %s", csi_json_type_name(e));
    json_int_t j = json_integer_value(e);
    if (j < 0 || j >= f->nnodes)
        return csi_json_fail(r, CS_ERR_INVALID, "node %" JSON_INTEGER_FORMAT " does not exist (nodes 0 to %" PRId64 ")", j,
                          f->nnodes - 1);
    *out = (int64_t)j;
    return CS_OK;
}

static cs_status df_read_curves(csi_json_reader *r, const json_t *root, cs_design_file *f)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "curves", true, &arr);
    if (st != CS_OK) return st;
    size_t n = json_array_size(arr);
    if (n == 0) return csi_json_fail_key(r, "curves", CS_ERR_INVALID, "must contain at least one curve");
    f->curves = cs_calloc(n, sizeof *f->curves);
    f->curve_nodes = cs_calloc(n, sizeof *f->curve_nodes);
    if (!f->curves || !f->curve_nodes) return csi_scn_nomem(r);
    f->ncurves = (int64_t)n;
    size_t mark = csi_json_push_key(r, "curves");
    for (size_t c = 0; c < n && st == CS_OK; ++c) {
        size_t inner = csi_json_push_index(r, c);
        const json_t *v = json_array_get(arr, c);
        size_t m = json_is_array(v) ? json_array_size(v) : 0;
        if (!json_is_array(v))
            st = csi_json_fail(r, CS_ERR_PARSE, "expected an array of node indices, got %s", csi_json_type_name(v));
        else if (m < 2)
            st = csi_json_fail(r, CS_ERR_INVALID, "a curve needs at least two nodes, got %zu", m);
        else if (!(f->curve_nodes[c] = cs_malloc(sizeof(int64_t) * m)))
            st = csi_scn_nomem(r);
        bool closed = false; /* a closed curve repeats its first node at the end (and only there) */
        for (size_t k = 0; k < m && st == CS_OK; ++k) {
            size_t e = csi_json_push_index(r, k);
            st = df_node_index(r, json_array_get(v, k), f, &f->curve_nodes[c][k]);
            closed = st == CS_OK && k + 1 == m && k > 0 && f->curve_nodes[c][k] == f->curve_nodes[c][0];
            if (closed && m < 4)
                st = csi_json_fail(r, CS_ERR_INVALID, "a closed curve (its first node repeated at the end) needs at "
                                   "least three nodes, got %zu", m - 1);
            for (size_t i = closed ? 1 : 0; i < k && st == CS_OK; ++i)
                if (f->curve_nodes[c][i] == f->curve_nodes[c][k])
                    st = csi_json_fail(r, CS_ERR_INVALID, "the curve passes node %" PRId64 " twice%s", f->curve_nodes[c][k],
                                       i == 0 ? " (a closed curve repeats its first node only at its end)" : "");
            if (st == CS_OK && k > 0) {
                const double *a = f->nodes + 2 * f->curve_nodes[c][k - 1], *b = f->nodes + 2 * f->curve_nodes[c][k];
                double l = hypot(b[0] - a[0], b[1] - a[1]), at = fabs(a[0]) + fabs(a[1]);
                if (!(l > 1e-12 * (1 + at)))
                    st = l > 0 ? csi_json_fail(r, CS_ERR_INVALID, "zero-length segment: nodes %" PRId64 " and %" PRId64
                                               " are %g m apart at coordinates of %g m, too close for double precision",
                                               f->curve_nodes[c][k - 1], f->curve_nodes[c][k], l, at)
                               : csi_json_fail(r, CS_ERR_INVALID, "zero-length segment: nodes %" PRId64 " and %" PRId64
                                               " are at the same place", f->curve_nodes[c][k - 1], f->curve_nodes[c][k]);
            }
            csi_json_pop(r, e);
        }
        f->curves[c] = (cs_design_curve){(int64_t)m - closed, f->curve_nodes[c], closed};
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* Fail with msg at curves[c][k] (at curves[c] when k < 0). */
static cs_status df_fail_at(csi_json_reader *r, int64_t c, int64_t k, const char *msg)
{
    char path[64];
    if (k >= 0) snprintf(path, sizeof path, "curves[%" PRId64 "][%" PRId64 "]", c, k);
    else snprintf(path, sizeof path, "curves[%" PRId64 "]", c);
    size_t mark = csi_json_push_key(r, path);
    cs_status st = csi_json_fail(r, CS_ERR_INVALID, "%s", msg);
    csi_json_pop(r, mark);
    return st;
}

/* Fail at nodes[i]. */
static cs_status df_fail_node(csi_json_reader *r, int64_t i, const char *msg)
{
    size_t mark = csi_json_push_key(r, "nodes");
    csi_json_push_index(r, (size_t)i);
    cs_status st = csi_json_fail(r, CS_ERR_INVALID, "%s", msg);
    csi_json_pop(r, mark);
    return st;
}

/* Every node on one or two curves (on one only at its end); the curve graph two-coloured. */
static cs_status df_check_topology(csi_json_reader *r, cs_design_file *f)
{
    int64_t nn = f->nnodes, nc = f->ncurves;
    int64_t *on = cs_malloc(sizeof(int64_t) * 2 * (size_t)nn), *len = cs_malloc(sizeof(int64_t) * (size_t)nc);
    const int64_t **seq = cs_malloc(sizeof(int64_t *) * (size_t)nc);
    f->family = cs_malloc(sizeof(int) * (size_t)nc);
    if (!on || !len || !seq || !f->family) {
        cs_free(on), cs_free(len), cs_free(seq);
        return csi_scn_nomem(r);
    }
    cs_status st = CS_OK;
    char msg[256];
    for (int64_t j = 0; j < 2 * nn; ++j) on[j] = -1;
    for (int64_t c = 0; c < nc && st == CS_OK; ++c)
        for (int64_t k = 0; k < f->curves[c].nnodes && st == CS_OK; ++k) {
            int64_t j = f->curve_nodes[c][k];
            if (on[2 * j] < 0) on[2 * j] = c;
            else if (on[2 * j + 1] < 0) on[2 * j + 1] = c;
            else {
                snprintf(msg, sizeof msg, "node %" PRId64 " is already on curves %" PRId64 " and %" PRId64
                         ": a node joins at most two curves", j, on[2 * j], on[2 * j + 1]);
                st = df_fail_at(r, c, k, msg);
            }
        }
    for (int64_t j = 0; j < nn && st == CS_OK; ++j) {
        if (on[2 * j] < 0) {
            st = df_fail_node(r, j, "the node is on no curve");
        } else if (on[2 * j + 1] < 0) {
            int64_t c = on[2 * j], m = f->curves[c].nnodes;
            bool closed = f->curves[c].closed;
            for (int64_t k = closed ? 0 : 1; k + (closed ? 0 : 1) < m && st == CS_OK; ++k)
                if (f->curve_nodes[c][k] == j) {
                    snprintf(msg, sizeof msg, closed ? "node %" PRId64 " is on this closed curve only (a closed curve "
                             "has no ends: every node on it must be a joint)" : "node %" PRId64 " is on this curve only, "
                             "but not at one of its ends (only a curve's end may be free)", j);
                    st = df_fail_at(r, c, k, msg);
                }
        }
    }
    for (int64_t c = 0; c < nc; ++c) len[c] = f->curves[c].nnodes, seq[c] = f->curves[c].nodes;
    csi_graph_conflict cf;
    cs_status cst = st == CS_OK ? csi_graph_two_colour_sequences(nc, len, seq, on, f->family, &cf) : CS_OK;
    if (cst == CS_ERR_NOMEM) {
        st = csi_scn_nomem(r);
    } else if (cst != CS_OK) {
        snprintf(msg, sizeof msg, "the curves are not bipartite: curves %" PRId64 " and %" PRId64
                 " cross at node %" PRId64 " but an odd cycle of crossings puts them in the same family",
                 cf.u, cf.v, cf.label);
        st = df_fail_at(r, cf.v, -1, msg);
    }
    cs_free(on), cs_free(len), cs_free(seq);
    return st;
}

static int df_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double df_chord(const cs_design_file *f, int64_t a, int64_t b)
{
    return hypot(f->nodes[2 * b] - f->nodes[2 * a], f->nodes[2 * b + 1] - f->nodes[2 * a + 1]);
}

/* The geometry bounds of the design note (cshell/design_format.h): f->spacing is the median node
 * spacing; a node all of whose segments are too long is named, else the first such segment. */
static cs_status df_check_geometry(csi_json_reader *r, cs_design_file *f)
{
    int64_t ns = 0, nn = f->nnodes;
    for (int64_t c = 0; c < f->ncurves; ++c) ns += cs_design_curve_nsegments(&f->curves[c]);
    double *len = cs_malloc(sizeof(double) * (size_t)(ns > nn ? ns : nn)), *shortest = cs_malloc(sizeof(double) * (size_t)nn);
    int64_t *near = cs_malloc(sizeof(int64_t) * (size_t)nn);
    if (!len || !shortest || !near) {
        cs_free(len), cs_free(shortest), cs_free(near);
        return csi_scn_nomem(r);
    }
    for (int64_t i = 0; i < nn; ++i) shortest[i] = INFINITY, near[i] = -1;
    int64_t s = 0;
    for (int64_t c = 0; c < f->ncurves; ++c)
        for (int64_t k = 0; k < cs_design_curve_nsegments(&f->curves[c]); ++k, ++s) {
            int64_t a = f->curve_nodes[c][k], b = f->curve_nodes[c][(k + 1) % f->curves[c].nnodes];
            len[s] = df_chord(f, a, b);
            if (len[s] < shortest[a]) shortest[a] = len[s], near[a] = b;
            if (len[s] < shortest[b]) shortest[b] = len[s], near[b] = a;
        }
    /* the median of the nodes' shortest segments: robust to a few far nodes, and to a far
     * cluster of several (whose segments to the rest would make half of all chords long) */
    memcpy(len, shortest, sizeof(double) * (size_t)nn);
    qsort(len, (size_t)nn, sizeof *len, df_cmp_double);
    double ell = nn % 2 ? len[nn / 2] : 0.5 * (len[nn / 2 - 1] + len[nn / 2]), lim = CS_DESIGN_MAX_RATIO * ell;
    f->spacing = ell;
    cs_status st = CS_OK;
    char msg[320];
    for (int64_t i = 0; i < nn && st == CS_OK; ++i) {
        const double *p = f->nodes + 2 * i;
        if (fmax(fabs(p[0]), fabs(p[1])) > CS_DESIGN_MAX_REACH * ell) {
            snprintf(msg, sizeof msg, "[%g, %g] is more than %g times the design's median node spacing (%g m) from the "
                     "origin, where double precision no longer resolves a segment", p[0], p[1], CS_DESIGN_MAX_REACH, ell);
            st = df_fail_node(r, i, msg);
        } else if (shortest[i] > lim) {
            snprintf(msg, sizeof msg, "[%g, %g] is %g m from its nearest neighbour on a curve (node %" PRId64 "), more "
                     "than %g times the design's median node spacing (%g m)", p[0], p[1], shortest[i], near[i],
                     CS_DESIGN_MAX_RATIO, ell);
            st = df_fail_node(r, i, msg);
        }
    }
    for (int64_t c = 0; c < f->ncurves && st == CS_OK; ++c)
        for (int64_t k = 0; k < cs_design_curve_nsegments(&f->curves[c]) && st == CS_OK; ++k) {
            int64_t a = f->curve_nodes[c][k], b = f->curve_nodes[c][(k + 1) % f->curves[c].nnodes];
            double l = df_chord(f, a, b);
            if (l <= lim) continue;
            snprintf(msg, sizeof msg, "the segment from node %" PRId64 " to node %" PRId64 " is %g m long, more than %g "
                     "times the design's median node spacing (%g m)", a, b, l, CS_DESIGN_MAX_RATIO, ell);
            st = df_fail_at(r, c, k + 1, msg);
        }
    cs_free(len), cs_free(shortest), cs_free(near);
    return st;
}

static cs_status df_read_offsets(csi_json_reader *r, const json_t *root, cs_design_file *f)
{
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "offsets", false, &arr);
    if (st != CS_OK || !arr) return st;
    int64_t ns = cs_design_nsegments(f->design), k = f->k;
    if ((int64_t)json_array_size(arr) != ns)
        return csi_json_fail_key(r, "offsets", CS_ERR_INVALID, "has %zu entries, but the design has %" PRId64
                              " segments (one list of %" PRId64 " offsets per segment, curve by curve)",
                              json_array_size(arr), ns, k);
    size_t mark = csi_json_push_key(r, "offsets");
    for (int64_t s = 0; s < ns && st == CS_OK; ++s) {
        size_t inner = csi_json_push_index(r, (size_t)s);
        const json_t *v = json_array_get(arr, (size_t)s);
        if (!json_is_array(v))
            st = csi_json_fail(r, CS_ERR_PARSE, "expected an array of %" PRId64 " offsets (m), got %s", k, csi_json_type_name(v));
        else if ((int64_t)json_array_size(v) != k)
            st = csi_json_fail(r, CS_ERR_INVALID, "expected %" PRId64 " offsets (control_points), got %zu", k,
                            json_array_size(v));
        double *o = f->q + cs_design_offset_index(f->design, s);
        for (int64_t i = 0; i < k && st == CS_OK; ++i) {
            size_t e = csi_json_push_index(r, (size_t)i);
            st = csi_json_as_number(r, json_array_get(v, (size_t)i), o + i);
            if (st == CS_OK && fabs(o[i]) > CS_DESIGN_MAX_RATIO * f->spacing)
                st = csi_json_fail(r, CS_ERR_INVALID, "%g m is more than %g times the design's median node spacing "
                                   "(%g m)", o[i], CS_DESIGN_MAX_RATIO, f->spacing);
            csi_json_pop(r, e);
        }
        csi_json_pop(r, inner);
    }
    csi_json_pop(r, mark);
    return st;
}

/* The boundary joints (the first or last joint along one of its two curves, free ends skipped) and
 * the per-node target weights: "target_weights" (nnodes numbers >= 0, default all 1), with at
 * least one positive weight on a joint, since free ends are not fitted to the target (the
 * weighted fitting term of design optimization, thesis §3.5, Fig. 3.7). */
static cs_status df_read_weights(csi_json_reader *r, const json_t *root, cs_design_file *f)
{
    int64_t nn = f->nnodes;
    f->weights = cs_malloc(sizeof(double) * (size_t)nn);
    f->boundary = cs_calloc((size_t)nn, sizeof(bool));
    if (!f->weights || !f->boundary) return csi_scn_nomem(r);
    for (int64_t c = 0; c < f->ncurves; ++c) { /* the first and the last joint along every open curve */
        const cs_design_curve *cv = &f->curves[c];
        int64_t first = -1, last = -1;
        if (cv->closed) continue;
        for (int64_t k = 0; k < cv->nnodes; ++k)
            if (cs_design_node_joint(f->design, cv->nodes[k]) >= 0) last = cv->nodes[k], first = first < 0 ? last : first;
        if (first >= 0) f->boundary[first] = f->boundary[last] = true;
    }
    for (int64_t i = 0; i < nn; ++i) f->weights[i] = 1;
    const json_t *arr = NULL;
    cs_status st = csi_json_array(r, root, "target_weights", false, &arr);
    if (st != CS_OK || !arr) return st;
    if ((int64_t)json_array_size(arr) != nn)
        return csi_json_fail_key(r, "target_weights", CS_ERR_INVALID,
                                 "has %zu entries, but the design has %" PRId64 " nodes (one weight per node)",
                                 json_array_size(arr), nn);
    size_t mark = csi_json_push_key(r, "target_weights");
    bool positive = false;
    for (int64_t i = 0; i < nn && st == CS_OK; ++i) {
        size_t e = csi_json_push_index(r, (size_t)i);
        st = csi_json_as_number(r, json_array_get(arr, (size_t)i), &f->weights[i]);
        if (st == CS_OK && !(f->weights[i] >= 0))
            st = csi_json_fail(r, CS_ERR_INVALID, "must be >= 0, got %g", f->weights[i]);
        positive = positive || (f->weights[i] > 0 && cs_design_node_joint(f->design, i) >= 0);
        csi_json_pop(r, e);
    }
    if (st == CS_OK && !positive)
        st = csi_json_fail(r, CS_ERR_INVALID, "every joint has weight 0 (at least one joint needs a positive weight)");
    csi_json_pop(r, mark);
    return st;
}

/* Keep value under key in f->extra (what the flat linkage file inherits); jansson drops a value it
 * cannot store (or a NULL one), which is out of memory. */
static cs_status df_keep(csi_json_reader *r, cs_design_file *f, const char *key, json_t *value)
{
    return json_object_set_new(f->extra, key, value) == 0 ? CS_OK : csi_scn_nomem(r);
}

/* actuation.nodes and pin_node as joint indices into the linkage ("joints" of the equivalent
 * linkage file), stored in extra as "actuation" and "pin_joint". */
static cs_status df_joint_of(csi_json_reader *r, const json_t *e, cs_design_file *f, int64_t *joint)
{
    int64_t node = 0;
    cs_status st = df_node_index(r, e, f, &node);
    if (st != CS_OK) return st;
    *joint = cs_design_node_joint(f->design, node);
    if (*joint < 0) return csi_json_fail(r, CS_ERR_INVALID, "node %" PRId64 " is a free end, not a joint", node);
    return CS_OK;
}

static cs_status df_read_actuation(csi_json_reader *r, const json_t *root, cs_design_file *f)
{
    const json_t *v = NULL, *arr = NULL;
    cs_status st = csi_json_object(r, root, "actuation", false, &v);
    if (st == CS_OK && v) {
        static const char *const keys[] = {"nodes", NULL};
        size_t mark = csi_json_push_key(r, "actuation");
        st = csi_json_check_object(r, v, keys);
        if (st == CS_OK) st = csi_json_array(r, v, "nodes", true, &arr);
        size_t n = arr ? json_array_size(arr) : 0;
        if (st == CS_OK && n < 1) st = csi_json_fail_key(r, "nodes", CS_ERR_INVALID, "must name at least one node");
        json_t *joints = json_array();
        if (!joints) st = csi_scn_nomem(r);
        size_t m2 = csi_json_push_key(r, "nodes");
        for (size_t k = 0; k < n && st == CS_OK; ++k) {
            size_t inner = csi_json_push_index(r, k);
            int64_t j = 0;
            st = df_joint_of(r, json_array_get(arr, k), f, &j);
            for (size_t m = 0; m < k && st == CS_OK; ++m)
                if (json_integer_value(json_array_get(joints, m)) == j)
                    st = csi_json_fail(r, CS_ERR_INVALID, "node %" JSON_INTEGER_FORMAT " is listed twice",
                                    json_integer_value(json_array_get(arr, k)));
            if (st == CS_OK && json_array_append_new(joints, json_integer(j)) != 0) st = csi_scn_nomem(r);
            csi_json_pop(r, inner);
        }
        csi_json_pop(r, m2);
        csi_json_pop(r, mark);
        if (st == CS_OK) st = df_keep(r, f, "actuation", json_pack("{s:o}", "joints", joints));
        else if (joints) json_decref(joints);
    }
    const json_t *pin = json_object_get(root, "pin_node");
    if (st == CS_OK && pin) {
        size_t mark = csi_json_push_key(r, "pin_node");
        int64_t j = 0;
        st = df_joint_of(r, pin, f, &j);
        if (st == CS_OK) st = df_keep(r, f, "pin_joint", json_integer(j));
        csi_json_pop(r, mark);
    }
    return st;
}

/* "symmetry": {"rotations": n, "centre": [x, y]}: the layout must be its own copy turned by 2π/n
 * (nodes and offsets within 1e-6 median node spacings), so that design optimization can keep it
 * (thesis §3.5, reduced variables; cs_design_symmetry_detect). */
static cs_status df_read_symmetry(csi_json_reader *r, const json_t *root, cs_design_file *f)
{
    static const char *const keys[] = {"rotations", "centre", NULL};
    const json_t *obj = NULL;
    cs_status st = csi_json_object(r, root, "symmetry", false, &obj);
    if (st != CS_OK || !obj) return st;
    size_t mark = csi_json_push_key(r, "symmetry");
    int64_t n = 0;
    double centre[2] = {0, 0};
    st = csi_json_check_object(r, obj, keys);
    if (st == CS_OK) st = csi_json_integer(r, obj, "rotations", true, 2, 1000, &n);
    if (st == CS_OK) st = csi_json_vector(r, obj, "centre", false, 2, centre);
    if (st == CS_OK) {
        cs_error e;
        cs_error_clear(&e);
        f->symmetry = cs_design_symmetry_detect(f->design, f->q, n, centre, 1e-6 * f->spacing, &e);
        const char *msg = strncmp(e.message, "symmetry: ", 10) == 0 ? e.message + 10 : e.message;
        if (!f->symmetry) st = csi_json_fail(r, e.status ? e.status : CS_ERR_INVALID, "%s", msg);
    }
    csi_json_pop(r, mark);
    return st;
}

static cs_status df_read(csi_json_reader *r, const json_t *root, cs_design_file *f)
{
    static const char *const keys[] = {"format",   "name",           "description", "materials", "sections",
                                       "material", "section",        "control_points", "edges_per_segment",
                                       "nodes",    "curves",         "offsets",     "actuation", "pin_node",
                                       "deployment", "stacking", "target_weights", "symmetry", NULL};
    const char *format = NULL, *name = NULL, *desc = NULL;
    cs_status st = csi_json_check_object(r, root, NULL);
    if (st == CS_OK) st = csi_json_string(r, root, "format", true, &format);
    if (st == CS_OK && strcmp(format, CS_DESIGN_FORMAT) != 0)
        st = csi_json_fail_key(r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s')", format,
                            CS_DESIGN_FORMAT);
    if (st == CS_OK) st = csi_json_check_object(r, root, keys);
    if (st == CS_OK) st = csi_json_string(r, root, "name", false, &name);
    if (st == CS_OK) st = csi_json_string(r, root, "description", false, &desc);
    if (st == CS_OK && name && !(f->name = cs_strdup(name))) st = csi_scn_nomem(r);
    f->extra = json_object();
    if (st == CS_OK && !f->extra) st = csi_scn_nomem(r);
    if (st == CS_OK && name) st = df_keep(r, f, "name", json_string(name));
    if (st == CS_OK && desc) st = df_keep(r, f, "description", json_string(desc));
    if (st == CS_OK)
        st = csi_scn_read_named(r, root, "materials", sizeof *f->materials, csi_scn_read_material,
                               (void **)&f->materials, &f->nmaterials);
    if (st == CS_OK)
        st = csi_scn_read_named(r, root, "sections", sizeof *f->sections, csi_scn_read_section, (void **)&f->sections,
                               &f->nsections);
    if (st == CS_OK) st = df_read_ref(r, root, "material", f, false, &f->material);
    if (st == CS_OK) st = df_read_ref(r, root, "section", f, true, &f->section);
    if (st == CS_OK) {
        static const char *const copied[] = {"materials", "sections", "material", "section", NULL};
        for (int k = 0; copied[k] && st == CS_OK; ++k)
            st = df_keep(r, f, copied[k], json_deep_copy(json_object_get(root, copied[k])));
        static const char *const optional[] = {"deployment", "stacking", NULL};
        for (int k = 0; optional[k] && st == CS_OK; ++k) {
            const json_t *v = json_object_get(root, optional[k]);
            if (v) st = df_keep(r, f, optional[k], json_deep_copy(v));
        }
    }
    if (st == CS_OK) {
        const cs_section *sec = f->sections[f->section].section;
        f->props = csi_scn_edge_props(&f->materials[f->material], sec);
        double ext[2];
        csi_scn_section_extent(sec, ext);
        f->width = ext[0], f->thickness = ext[1];
    }
    cs_design_def def = cs_design_def_default();
    int64_t k = def.control_points, N = def.edges_per_segment;
    if (st == CS_OK) st = csi_json_integer(r, root, "control_points", false, 0, 100, &k);
    if (st == CS_OK) st = csi_json_integer(r, root, "edges_per_segment", false, 5, 10000, &N);
    const json_t *nodes = NULL;
    if (st == CS_OK) st = csi_json_array(r, root, "nodes", true, &nodes);
    if (st == CS_OK) {
        size_t mark = csi_json_push_key(r, "nodes");
        st = csi_json_as_points(r, nodes, 2, 2, &f->nodes, &f->nnodes);
        csi_json_pop(r, mark);
    }
    if (st == CS_OK) st = df_read_curves(r, root, f);
    if (st == CS_OK) st = df_check_topology(r, f);
    if (st == CS_OK) st = df_check_geometry(r, f);
    if (st == CS_OK) {
        f->k = k;
        def.nnodes = f->nnodes, def.ncurves = f->ncurves, def.curves = f->curves;
        def.control_points = k, def.edges_per_segment = N;
        f->def = def;
        cs_error e;
        cs_error_clear(&e);
        f->design = cs_design_create(&def, &e);
        if (!f->design) {
            size_t mark = csi_json_push_key(r, "curves");
            st = csi_json_fail(r, e.status ? e.status : CS_ERR_INVALID, "%s", e.message);
            csi_json_pop(r, mark);
        }
    }
    if (st == CS_OK) {
        f->q = cs_calloc((size_t)cs_design_nvars(f->design), sizeof(double));
        if (!f->q) st = csi_scn_nomem(r);
        else memcpy(f->q, f->nodes, sizeof(double) * 2 * (size_t)f->nnodes);
    }
    if (st == CS_OK) st = df_read_offsets(r, root, f);
    if (st == CS_OK) st = df_read_actuation(r, root, f);
    if (st == CS_OK) st = df_read_weights(r, root, f);
    if (st == CS_OK) st = df_read_symmetry(r, root, f);
    if (st == CS_OK) {
        /* the flat linkage once: spline degeneracies and what the linkage reader checks */
        cs_error e;
        cs_error_clear(&e);
        cs_linkage_file *lf = cs_design_file_linkage(f, &e);
        if (!lf) {
            /* the linkage reader names the source already; keep only its message after it */
            const char *msg = e.message;
            size_t n = strlen(r->source);
            if (strncmp(msg, r->source, n) == 0 && strncmp(msg + n, ": ", 2) == 0) msg += n + 2;
            st = csi_json_fail(r, e.status ? e.status : CS_ERR_INVALID, "%s", msg);
        }
        cs_linkage_file_destroy(&lf);
    }
    return st;
}

cs_design_file *cs_design_file_parse(const char *text, const char *source, cs_error *err)
{
    csi_json_reader r;
    csi_json_init(&r, source ? source : "<design>", err);
    if (!text) {
        csi_json_fail(&r, CS_ERR_INVALID, "no design text");
        return NULL;
    }
    json_t *root = csi_json_parse(&r, text);
    if (!root) return NULL;
    cs_design_file *f = cs_calloc(1, sizeof *f);
    cs_status st = f && (f->source = cs_strdup(r.source)) ? df_read(&r, root, f) : csi_scn_nomem(&r);
    if (st == CS_OK) f->root = json_incref(root);
    json_decref(root);
    if (st != CS_OK) cs_design_file_destroy(&f);
    return f;
}

cs_design_file *cs_design_file_load(const char *path, cs_error *err)
{
    if (!path) {
        cs_error_set(err, CS_ERR_INVALID, "no design path");
        return NULL;
    }
    char *text = cs_read_file(path, NULL, err);
    if (!text) return NULL;
    cs_design_file *f = cs_design_file_parse(text, path, err);
    cs_free(text);
    return f;
}

/* ---------------------------------------------------------------------------------- */
/* The flat linkage */

static json_t *df_point(const double *p) { return json_pack("[f,f,f]", p[0], p[1], p[2]); }

cs_linkage_file *cs_design_file_linkage(const cs_design_file *f, cs_error *err)
{
    csi_json_use_allocator();
    cs_design_linkage dl;
    cs_status st = cs_design_to_linkage_def(f->design, f->q, &f->props, &dl, err);
    if (st != CS_OK) return NULL;
    uint64_t failures = cs_alloc_stats_get().failures;
    json_t *root = json_deep_copy(f->extra);
    json_t *joints = json_array(), *rods = json_array();
    if (!root || !joints || !rods) {
        if (root) json_decref(root);
        if (joints) json_decref(joints);
        if (rods) json_decref(rods);
        cs_design_linkage_free(&dl);
        cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        return NULL;
    }
    json_object_set_new(root, "format", json_string(CS_LINKAGE_FORMAT));
    json_object_set_new(root, "edges_per_segment", json_integer(f->def.edges_per_segment));
    for (int64_t j = 0; j < dl.def.njoints; ++j) json_array_append_new(joints, df_point(dl.joint_positions + 3 * j));
    int64_t s = 0;
    for (int64_t c = 0; c < f->ncurves; ++c) {
        const cs_design_curve *cv = &f->curves[c];
        json_t *rod = json_object(), *rj = json_array(), *segs = json_array();
        for (int64_t k = 0; k < cv->nnodes; ++k) {
            int64_t j = cs_design_node_joint(f->design, cv->nodes[k]);
            if (j >= 0) json_array_append_new(rj, json_integer(j));
        }
        json_object_set_new(rod, "joints", rj);
        int64_t nseg = cs_design_curve_nsegments(cv);
        const cs_linkage_segment_def *first = &dl.segments[s], *last = &dl.segments[s + nseg - 1];
        if (cv->closed) json_object_set_new(rod, "closed", json_true());
        if (first->joint_start < 0) json_object_set_new(rod, "start", df_point(first->free_start));
        if (last->joint_end < 0) json_object_set_new(rod, "end", df_point(last->free_end));
        for (int64_t k = 0; k < nseg; ++k, ++s) {
            const cs_linkage_segment_def *sd = &dl.segments[s];
            json_t *pts = json_array();
            for (int64_t i = 0; i < sd->npoints; ++i) json_array_append_new(pts, df_point(sd->points + 3 * i));
            json_array_append_new(segs, json_pack("{s:o}", "points", pts));
        }
        json_object_set_new(rod, "segments", segs);
        json_array_append_new(rods, rod);
    }
    json_object_set_new(root, "joints", joints);
    json_object_set_new(root, "rods", rods);
    cs_design_linkage_free(&dl);
    char *text = csi_json_dump(root, JSON_COMPACT | JSON_REAL_PRECISION(17), failures, "design linkage", err);
    if (!text) return NULL;
    cs_linkage_file *lf = cs_linkage_file_parse(text, f->source ? f->source : "<design>", err);
    cs_free(text);
    return lf;
}

cs_linkage_file *cs_design_or_linkage_load(const char *path, cs_error *err)
{
    if (!path) {
        cs_error_set(err, CS_ERR_INVALID, "no linkage path");
        return NULL;
    }
    char *text = cs_read_file(path, NULL, err);
    if (!text) return NULL;
    csi_json_reader r;
    csi_json_init(&r, path, err);
    json_t *root = csi_json_parse(&r, text);
    if (!root) {
        cs_free(text);
        return NULL;
    }
    const json_t *fmt = json_is_object(root) ? json_object_get(root, "format") : NULL;
    const char *name = json_is_string(fmt) ? json_string_value(fmt) : NULL;
    bool design = name && strcmp(name, CS_DESIGN_FORMAT) == 0;
    cs_linkage_file *lf = NULL;
    if (name && !design && strcmp(name, CS_LINKAGE_FORMAT) != 0) { /* both are accepted: say so */
        csi_json_fail_key(&r, "format", CS_ERR_PARSE, "unsupported format '%s' (expected '%s' or '%s')", name,
                          CS_LINKAGE_FORMAT, CS_DESIGN_FORMAT);
        json_decref(root);
        cs_free(text);
        return NULL;
    }
    if (root) json_decref(root);
    if (design) {
        cs_design_file *f = cs_design_file_parse(text, path, err);
        if (f) {
            lf = cs_design_file_linkage(f, err);
            cs_design_file_destroy(&f);
        }
    } else {
        lf = cs_linkage_file_parse(text, path, err);
    }
    cs_free(text);
    return lf;
}
