/* OBJ line-graph import: vertices and `l` lines to rods, joints and segments (design note in
 * cshell/linkage_obj.h). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/linkage_obj.h"
#include "geom/vec3.h"

#define MAX_VALENCE 4

cs_linkage_obj_def cs_linkage_obj_def_default(void)
{
    return (cs_linkage_obj_def){
        .props = {0, {0, 0, 0}, 0, 0},
        .scale = 1.0,
        .continue_angle_deg = 180.0,
        .edges_per_segment = 10,
    };
}

void cs_linkage_obj_free(cs_linkage_obj *obj)
{
    if (!obj) return;
    cs_free(obj->vertex_joint), cs_free(obj->joint_vertex), cs_free(obj->joint_positions);
    cs_free(obj->segments), cs_free(obj->points);
    memset(obj, 0, sizeof *obj);
}

/* ---- parsing --------------------------------------------------------------------------- */

typedef struct graph {
    int64_t nv, ne, cap_v, cap_e;
    double *v;      /* 3 nv */
    int64_t *vline; /* source line of each vertex */
    int64_t *e;     /* 2 ne vertex indices (0-based) */
    int64_t *eraw;  /* 2 ne: the same as written in the file (1-based, or negative relative), for messages */
    int64_t *eline; /* source line of each line */
} graph;

static void graph_free(graph *g)
{
    cs_free(g->v), cs_free(g->vline), cs_free(g->e), cs_free(g->eraw), cs_free(g->eline);
}

/* An index as the file wrote it, for messages: "3", or "-2 (vertex 5)" for a relative one. */
static const char *raw_index(int64_t raw, int64_t resolved, char *buf, size_t size)
{
    if (raw > 0) snprintf(buf, size, "%lld", (long long)raw);
    else snprintf(buf, size, "%lld (vertex %lld)", (long long)raw, (long long)(resolved + 1));
    return buf;
}

/* Room for need records in the parallel arrays *p (elem bytes each) and *line (their source
 * lines), both of capacity *cap, grown geometrically: a 10^5-index `l` record must not
 * reallocate per index. */
static bool grow(void **p, int64_t **line, int64_t *cap, int64_t need, size_t elem)
{
    if (need <= *cap) return true;
    int64_t c = *cap ? 2 * *cap : 256;
    while (c < need) c *= 2;
    void *q = cs_realloc(*p, (size_t)c * elem);
    if (!q) return false;
    *p = q;
    int64_t *l = cs_realloc(*line, (size_t)c * sizeof *l);
    if (!l) return false;
    *line = l, *cap = c;
    return true;
}

/* Next whitespace-separated token of s (advanced past it); NULL at the end. */
static char *token(char **s)
{
    char *p = *s;
    while (*p == ' ' || *p == '\t') ++p;
    if (!*p) return *s = p, NULL;
    char *t = p;
    while (*p && *p != ' ' && *p != '\t') ++p;
    if (*p) *p++ = '\0';
    *s = p;
    return t;
}

static bool parse_double(const char *t, double *x)
{
    char *end;
    errno = 0;
    *x = strtod(t, &end);
    return end != t && *end == '\0' && errno != ERANGE && isfinite(*x);
}

/* An OBJ vertex reference: 1-based, or negative relative to the vertices read so far; an
 * optional "/texture/normal" tail is ignored. Stores the 0-based index (may be out of range,
 * checked once every vertex is known). */
static bool parse_index(char *t, int64_t nv_so_far, int64_t *out, int64_t *raw)
{
    char *slash = strchr(t, '/');
    if (slash) *slash = '\0';
    char *end;
    errno = 0;
    long long i = strtoll(t, &end, 10);
    if (end == t || *end != '\0' || errno == ERANGE || i == 0) return false;
    *out = i > 0 ? (int64_t)i - 1 : nv_so_far + (int64_t)i;
    *raw = (int64_t)i;
    return true;
}

static cs_status parse_text(const char *text, const char *src, graph *g, cs_error *err)
{
    size_t n = strlen(text);
    char *buf = cs_malloc(n + 1);
    if (!buf) return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    memcpy(buf, text, n + 1);
    cs_status st = CS_OK;
    int64_t lineno = 0;
    for (char *line = buf; line && st == CS_OK;) {
        char *next = strchr(line, '\n');
        if (next) *next++ = '\0';
        ++lineno;
        char *hash = strchr(line, '#');
        if (hash) *hash = '\0';
        for (char *c = line; *c; ++c)
            if (*c == '\r' || *c == '\f' || *c == '\v') *c = ' ';
        char *s = line, *kw = token(&s);
        if (kw && strcmp(kw, "v") == 0) {
            double x[4];
            int k = 0;
            char *t;
            bool ok = true;
            while ((t = token(&s)) && ok) {
                if (k >= 4 || !parse_double(t, &x[k])) ok = false;
                ++k;
            }
            if (!ok || k < 3) {
                st = cs_error_set(err, CS_ERR_PARSE, "%s:%lld: malformed vertex: expected 'v x y z' with finite numbers",
                                  src, (long long)lineno);
                break;
            }
            if (!grow((void **)&g->v, &g->vline, &g->cap_v, g->nv + 1, 3 * sizeof(double))) {
                st = cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
                break;
            }
            memcpy(g->v + 3 * g->nv, x, 3 * sizeof(double));
            g->vline[g->nv++] = lineno;
        } else if (kw && strcmp(kw, "l") == 0) {
            /* `l a b c ...` is a polyline: consecutive pairs are lines */
            int64_t prev = -1, prev_raw = 0, count = 0, idx, raw;
            char *t;
            while ((t = token(&s))) {
                if (!parse_index(t, g->nv, &idx, &raw)) {
                    st = cs_error_set(err, CS_ERR_PARSE, "%s:%lld: malformed line: '%s' is not a vertex index",
                                      src, (long long)lineno, t);
                    break;
                }
                if (raw < 0 && idx < 0) { /* relative: only the vertices read so far count */
                    st = cs_error_set(err, CS_ERR_PARSE, "%s:%lld: vertex index %lld is out of range (%lld vertices "
                                      "before this line)", src, (long long)lineno, (long long)raw, (long long)g->nv);
                    break;
                }
                if (count++ > 0) {
                    int64_t cap = g->cap_e;
                    bool ok = grow((void **)&g->e, &g->eline, &g->cap_e, g->ne + 1, 2 * sizeof(int64_t));
                    if (ok && g->cap_e != cap) { /* the indices as written, beside them */
                        int64_t *raws = cs_realloc(g->eraw, (size_t)g->cap_e * 2 * sizeof *raws);
                        if (raws) g->eraw = raws;
                        else ok = false;
                    }
                    if (!ok) {
                        st = cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
                        break;
                    }
                    g->e[2 * g->ne] = prev, g->e[2 * g->ne + 1] = idx;
                    g->eraw[2 * g->ne] = prev_raw, g->eraw[2 * g->ne + 1] = raw;
                    g->eline[g->ne++] = lineno;
                }
                prev = idx, prev_raw = raw;
            }
            if (st == CS_OK && count < 2)
                st = cs_error_set(err, CS_ERR_PARSE, "%s:%lld: malformed line: expected 'l i j' with two vertex indices",
                                  src, (long long)lineno);
        }
        /* other records (o, g, s, usemtl, f, vt, ...) carry nothing for a line graph */
        line = next;
    }
    cs_free(buf);
    return st;
}

typedef struct edge_key {
    int64_t a, b, e;
} edge_key;

static int cmp_key(const void *x, const void *y)
{
    const edge_key *p = x, *q = y;
    if (p->a != q->a) return (p->a > q->a) - (p->a < q->a);
    if (p->b != q->b) return (p->b > q->b) - (p->b < q->b);
    return (p->e > q->e) - (p->e < q->e);
}

/* Indices in range, no zero-length and no duplicate lines. */
static cs_status check_lines(const graph *g, const char *src, cs_error *err)
{
    if (g->ne == 0) return cs_error_set(err, CS_ERR_PARSE, "%s: no 'l' records (not a line graph)", src);
    char ra[64], rb[64];
    for (int64_t e = 0; e < g->ne; ++e) {
        int64_t a = g->e[2 * e], b = g->e[2 * e + 1];
        for (int k = 0; k < 2; ++k) {
            int64_t i = k ? b : a;
            if (i < 0 || i >= g->nv)
                return cs_error_set(err, CS_ERR_PARSE, "%s:%lld: vertex index %lld is out of range (%lld vertices)",
                                    src, (long long)g->eline[e], (long long)g->eraw[2 * e + k], (long long)g->nv);
        }
        double d[3];
        v3_sub(g->v + 3 * b, g->v + 3 * a, d);
        if (a == b || !(v3_norm(d) > 0))
            return cs_error_set(err, CS_ERR_PARSE, "%s:%lld: zero-length line between vertices %s and %s", src,
                                (long long)g->eline[e], raw_index(g->eraw[2 * e], a, ra, sizeof ra),
                                raw_index(g->eraw[2 * e + 1], b, rb, sizeof rb));
    }
    edge_key *k = cs_malloc((size_t)g->ne * sizeof *k);
    if (!k) return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    for (int64_t e = 0; e < g->ne; ++e) {
        int64_t a = g->e[2 * e], b = g->e[2 * e + 1];
        k[e] = (edge_key){a < b ? a : b, a < b ? b : a, e};
    }
    qsort(k, (size_t)g->ne, sizeof *k, cmp_key);
    cs_status st = CS_OK;
    for (int64_t i = 1; i < g->ne && st == CS_OK; ++i)
        if (k[i].a == k[i - 1].a && k[i].b == k[i - 1].b)
            st = cs_error_set(err, CS_ERR_PARSE, "%s:%lld: duplicate line between vertices %s and %s (first at line %lld)",
                              src, (long long)g->eline[k[i].e],
                              raw_index(g->eraw[2 * k[i].e], g->e[2 * k[i].e], ra, sizeof ra),
                              raw_index(g->eraw[2 * k[i].e + 1], g->e[2 * k[i].e + 1], rb, sizeof rb),
                              (long long)g->eline[k[i - 1].e]);
    cs_free(k);
    return st;
}

/* ---- rods ------------------------------------------------------------------------------ */

/* Topology work arrays. An "end" is 2 e + k: line e at its vertex e[2 e + k]. */
typedef struct topo {
    int64_t *start, *ends; /* CSR: ends incident to each vertex */
    int64_t *partner;      /* per end: the end continuing the same rod, or -1 */
    int64_t *rod;          /* per line: rod id */
    int64_t *seq, *seq_off; /* rod vertex sequences (nrods + 1 offsets) */
    int64_t nrods;
} topo;

static void topo_free(topo *t)
{
    cs_free(t->start), cs_free(t->ends), cs_free(t->partner), cs_free(t->rod), cs_free(t->seq), cs_free(t->seq_off);
}

static int64_t end_vertex(const graph *g, int64_t end) { return g->e[end]; }

/* Unit direction of line (end / 2) leaving its vertex at end. */
static void end_dir(const graph *g, int64_t end, double d[3])
{
    const double *p = g->v + 3 * g->e[end], *q = g->v + 3 * g->e[end ^ 1];
    v3_sub(q, p, d);
    v3_normalize(d);
}

/* Pair the ends at every vertex: most opposite first (design note). */
static cs_status pair_ends(const graph *g, const cs_linkage_obj_def *o, const char *src, topo *t, cs_error *err)
{
    double cos_cont = cos(o->continue_angle_deg * CS_PI / 180.0);
    for (int64_t v = 0; v < g->nv; ++v) {
        int64_t n = t->start[v + 1] - t->start[v];
        const int64_t *en = t->ends + t->start[v];
        if (n > MAX_VALENCE)
            return cs_error_set(err, CS_ERR_INVALID,
                                "%s:%lld: vertex %lld has %lld lines; at most %d (two rods crossing) are supported",
                                src, (long long)g->vline[v], (long long)(v + 1), (long long)n, MAX_VALENCE);
        if (n < 2) continue;
        double d[MAX_VALENCE][3], c[MAX_VALENCE][MAX_VALENCE];
        for (int64_t i = 0; i < n; ++i) end_dir(g, en[i], d[i]);
        for (int64_t i = 0; i < n; ++i)
            for (int64_t j = 0; j < n; ++j) c[i][j] = v3_dot(d[i], d[j]);
        bool used[MAX_VALENCE] = {false};
        for (int pairs = 0; pairs < n / 2; ++pairs) {
            int64_t bi = -1, bj = -1;
            for (int64_t i = 0; i < n; ++i)
                for (int64_t j = i + 1; j < n; ++j)
                    if (!used[i] && !used[j] && (bi < 0 || c[i][j] < c[bi][bj])) bi = i, bj = j;
            /* at valence 2 the angle decides between one rod and a corner of two */
            if (n == 2 && !(o->continue_angle_deg < 180.0 && c[bi][bj] < cos_cont)) break;
            used[bi] = used[bj] = true;
            t->partner[en[bi]] = en[bj], t->partner[en[bj]] = en[bi];
        }
    }
    return CS_OK;
}

/* Walk every rod: its lines get a rod id and its vertices a sequence (closed rods repeat the
 * first vertex at the end). */
static cs_status trace_rods(const graph *g, const char *src, topo *t, cs_error *err)
{
    t->seq = cs_malloc((size_t)(2 * g->ne) * sizeof(int64_t));
    t->seq_off = cs_malloc((size_t)(g->ne + 1) * sizeof(int64_t));
    if (!t->seq || !t->seq_off) return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    for (int64_t e = 0; e < g->ne; ++e) t->rod[e] = -1;
    int64_t len = 0;
    t->nrods = 0;
    t->seq_off[0] = 0;
    for (int64_t e0 = 0; e0 < g->ne; ++e0) {
        if (t->rod[e0] >= 0) continue;
        /* back up to the rod's first end (the end with no partner), or stay on a closed rod */
        int64_t first = 2 * e0; /* end where the walk enters its line */
        for (int64_t steps = 0; steps < g->ne; ++steps) {
            int64_t p = t->partner[first];
            if (p < 0 || p / 2 == e0) break;
            first = p ^ 1;
        }
        int64_t id = t->nrods++, cur = first;
        t->seq[len++] = end_vertex(g, cur);
        for (;;) {
            int64_t e = cur / 2;
            t->rod[e] = id;
            t->seq[len++] = end_vertex(g, cur ^ 1);
            int64_t p = t->partner[cur ^ 1];
            if (p < 0 || p == first) break;
            cur = p;
        }
        t->seq_off[t->nrods] = len;
    }
    return CS_OK;
}

/* ---- assembly -------------------------------------------------------------------------- */

static cs_status build_def(const graph *g, const cs_linkage_obj_def *o, const char *src, topo *t,
                           cs_linkage_obj *out, cs_error *err)
{
    int64_t nv = g->nv;
    int64_t *nrods_at = cs_calloc((size_t)nv, sizeof(int64_t)), *rod_at = cs_malloc((size_t)nv * sizeof(int64_t));
    out->vertex_joint = cs_malloc((size_t)nv * sizeof(int64_t));
    if (!nrods_at || !rod_at || !out->vertex_joint) {
        cs_free(nrods_at), cs_free(rod_at);
        return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    }
    /* distinct rods touching each vertex: a joint where two meet */
    for (int64_t r = 0; r < t->nrods; ++r)
        for (int64_t i = t->seq_off[r]; i < t->seq_off[r + 1]; ++i) {
            int64_t v = t->seq[i];
            if (nrods_at[v] == 0) rod_at[v] = r, nrods_at[v] = 1;
            else if (rod_at[v] != r) nrods_at[v] = 2;
        }
    cs_status st = CS_OK;
    int64_t nj = 0;
    for (int64_t v = 0; v < nv && st == CS_OK; ++v) {
        int64_t valence = t->start[v + 1] - t->start[v];
        out->vertex_joint[v] = nrods_at[v] >= 2 ? nj++ : -1;
        /* on one rod only, a vertex must be a free end or a plain pass-through */
        bool simple = valence <= 1 || (valence == 2 && t->partner[t->ends[t->start[v]]] >= 0);
        if (nrods_at[v] == 1 && !simple)
            st = cs_error_set(err, CS_ERR_INVALID,
                              "%s:%lld: vertex %lld: rod %lld meets itself there (it crosses or touches itself)", src,
                              (long long)g->vline[v], (long long)(v + 1), (long long)rod_at[v]);
    }
    cs_free(nrods_at), cs_free(rod_at);
    if (st != CS_OK) return st;
    if (nj == 0) return cs_error_set(err, CS_ERR_INVALID, "%s: no joints: no two rods meet at a vertex", src);

    out->joint_vertex = cs_malloc((size_t)nj * sizeof(int64_t));
    out->joint_positions = cs_malloc((size_t)(3 * nj) * sizeof(double));
    /* at most one segment per line; points: at most every sequence entry plus one per segment */
    out->segments = cs_malloc((size_t)g->ne * sizeof(cs_linkage_segment_def));
    out->points = cs_malloc((size_t)(3 * (t->seq_off[t->nrods] + g->ne)) * sizeof(double));
    if (!out->joint_vertex || !out->joint_positions || !out->segments || !out->points)
        return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    for (int64_t v = 0; v < nv; ++v)
        if (out->vertex_joint[v] >= 0) {
            int64_t j = out->vertex_joint[v];
            out->joint_vertex[j] = v;
            v3_scale(g->v + 3 * v, o->scale, out->joint_positions + 3 * j);
        }

    int64_t ns = 0, np = 0, nfree = 0;
    int64_t *rot = cs_malloc((size_t)(g->ne + 1) * sizeof(int64_t));
    if (!rot) return cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    for (int64_t r = 0; r < t->nrods && st == CS_OK; ++r) {
        const int64_t *w = t->seq + t->seq_off[r];
        int64_t m = t->seq_off[r + 1] - t->seq_off[r]; /* vertices, closed rods repeat the first */
        /* open rods cannot return to their first vertex (that vertex would have failed the
         * meets-itself check above), so this is a closed rod */
        bool closed = w[0] == w[m - 1];
        /* a closed rod (every vertex paired) starts over at one of its joints */
        if (closed) {
            int64_t s0 = -1;
            for (int64_t i = 0; i < m - 1 && s0 < 0; ++i)
                if (out->vertex_joint[w[i]] >= 0) s0 = i;
            if (s0 < 0) {
                st = cs_error_set(err, CS_ERR_INVALID, "%s:%lld: the closed rod through vertex %lld meets no other rod",
                                  src, (long long)g->vline[w[0]], (long long)(w[0] + 1));
                break;
            }
            for (int64_t i = 0; i < m - 1; ++i) rot[i] = w[(s0 + i) % (m - 1)];
            rot[m - 1] = rot[0];
            w = rot;
        }
        int64_t a = 0;
        for (int64_t b = 1; b < m; ++b) {
            if (b < m - 1 && out->vertex_joint[w[b]] < 0) continue;
            cs_linkage_segment_def *s = &out->segments[ns++];
            *s = cs_linkage_segment_def_default();
            s->joint_start = out->vertex_joint[w[a]], s->joint_end = out->vertex_joint[w[b]];
            if (s->joint_start < 0 && s->joint_end < 0) {
                st = cs_error_set(err, CS_ERR_INVALID,
                                  "%s:%lld: the rod from vertex %lld to vertex %lld meets no other rod", src,
                                  (long long)g->vline[w[a]], (long long)(w[a] + 1), (long long)(w[b] + 1));
                break;
            }
            if (s->joint_start < 0) v3_scale(g->v + 3 * w[a], o->scale, s->free_start), ++nfree;
            if (s->joint_end < 0) v3_scale(g->v + 3 * w[b], o->scale, s->free_end), ++nfree;
            if (b - a > 1) { /* a bent rod through vertices on it alone: its rest polyline */
                s->npoints = b - a + 1;
                s->points = out->points + 3 * np;
                for (int64_t i = a; i <= b; ++i, ++np) v3_scale(g->v + 3 * w[i], o->scale, out->points + 3 * np);
            }
            s->props = o->props;
            s->rod = r;
            a = b;
        }
    }
    cs_free(rot);
    if (st != CS_OK) return st;
    out->nrods = t->nrods;
    out->nfree_ends = nfree;
    cs_linkage_def d = cs_linkage_def_default();
    d.njoints = nj, d.joint_positions = out->joint_positions;
    d.nsegments = ns, d.segments = out->segments;
    d.edges_per_segment = o->edges_per_segment;
    out->def = d;
    return CS_OK;
}

static cs_status check_opts(const cs_linkage_obj_def *o, const char *src, cs_error *err)
{
    if (!o) return cs_error_set(err, CS_ERR_INVALID, "%s: import options are NULL", src);
    const cs_rod_edge_props *p = &o->props;
    double v[6] = {p->EA, p->B[0], p->B[1], p->B[2], p->GJ, p->rhoA};
    if (!cs_all_finite(v, 6) || !(p->EA > 0) || !(p->B[0] > 0) || !(p->B[2] > 0) || !(p->GJ > 0) || p->rhoA < 0)
        return cs_error_set(err, CS_ERR_INVALID, "%s: edge properties must be finite with EA, B[0], B[2], GJ > 0",
                            src);
    if (!(isfinite(o->scale) && o->scale > 0))
        return cs_error_set(err, CS_ERR_INVALID, "%s: scale must be finite and positive (got %g)", src, o->scale);
    if (!(o->continue_angle_deg >= 0 && o->continue_angle_deg <= 180))
        return cs_error_set(err, CS_ERR_INVALID, "%s: continue_angle_deg must be in [0, 180] (got %g)", src,
                            o->continue_angle_deg);
    return CS_OK;
}

cs_status cs_linkage_def_from_obj_text(const char *text, const char *source, const cs_linkage_obj_def *opts,
                                       cs_linkage_obj *out, cs_error *err)
{
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "OBJ import: output is NULL");
    memset(out, 0, sizeof *out);
    const char *src = source ? source : "<obj>";
    if (!text) return cs_error_set(err, CS_ERR_INVALID, "%s: text is NULL", src);
    cs_status st = check_opts(opts, src, err);
    if (st != CS_OK) return st;
    graph g = {0};
    topo t = {0};
    st = parse_text(text, src, &g, err);
    if (st == CS_OK) st = check_lines(&g, src, err);
    if (st == CS_OK) {
        t.start = cs_calloc((size_t)g.nv + 1, sizeof(int64_t));
        t.ends = cs_malloc((size_t)(2 * g.ne) * sizeof(int64_t));
        t.partner = cs_malloc((size_t)(2 * g.ne) * sizeof(int64_t));
        t.rod = cs_malloc((size_t)g.ne * sizeof(int64_t));
        if (!t.start || !t.ends || !t.partner || !t.rod) st = cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
    }
    if (st == CS_OK) {
        for (int64_t i = 0; i < 2 * g.ne; ++i) ++t.start[g.e[i] + 1], t.partner[i] = -1;
        for (int64_t v = 0; v < g.nv; ++v) t.start[v + 1] += t.start[v];
        int64_t *fill = cs_malloc((size_t)(g.nv + 1) * sizeof(int64_t));
        if (!fill) st = cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", src);
        else {
            memcpy(fill, t.start, (size_t)(g.nv + 1) * sizeof(int64_t));
            for (int64_t i = 0; i < 2 * g.ne; ++i) t.ends[fill[g.e[i]]++] = i;
            cs_free(fill);
        }
    }
    if (st == CS_OK) st = pair_ends(&g, opts, src, &t, err);
    if (st == CS_OK) st = trace_rods(&g, src, &t, err);
    if (st == CS_OK) st = build_def(&g, opts, src, &t, out, err);
    out->nvertices = g.nv, out->nlines = g.ne;
    topo_free(&t);
    graph_free(&g);
    if (st != CS_OK) cs_linkage_obj_free(out);
    return st;
}

cs_status cs_linkage_def_from_obj(const char *path, const cs_linkage_obj_def *opts, cs_linkage_obj *out,
                                  cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (out) memset(out, 0, sizeof *out);
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "OBJ import: path is NULL");
    char *text = cs_read_file(path, NULL, err);
    if (!text) return err ? err->status : CS_ERR_IO;
    cs_status st = cs_linkage_def_from_obj_text(text, path, opts, out, err);
    cs_free(text);
    return st;
}
