/* OBJ surfaces into triangle meshes: `v`, `vt` and `f` records, polygons as fans, per-vertex
 * texture coordinates with seam vertices copied (design note in cshell/trimesh_format.h). */
#include <stdio.h>
#include <string.h>

#include "io/trimesh_read.h"

/* A growing array of int64_t or double. */
typedef struct ivec {
    int64_t *p;
    int64_t n, cap;
} ivec;
typedef struct dvec {
    double *p;
    int64_t n, cap;
} dvec;

static bool reserve_bytes(void **p, int64_t *cap, int64_t need, size_t elem)
{
    if (need <= *cap) return true;
    int64_t c = *cap ? 2 * *cap : 256;
    while (c < need) c *= 2;
    void *q = cs_realloc(*p, (size_t)c * elem);
    if (!q) return false;
    *p = q, *cap = c;
    return true;
}

static bool ipush(ivec *v, int64_t x)
{
    if (!reserve_bytes((void **)&v->p, &v->cap, v->n + 1, sizeof *v->p)) return false;
    v->p[v->n++] = x;
    return true;
}

static bool dpush(dvec *v, const double *x, int k)
{
    if (!reserve_bytes((void **)&v->p, &v->cap, v->n + k, sizeof *v->p)) return false;
    memcpy(v->p + v->n, x, (size_t)k * sizeof *x);
    v->n += k;
    return true;
}

/* What the records hold: vertices, texture coordinates, and the faces' corners. */
typedef struct obj {
    dvec v, vt;           /* 3 per vertex (scaled), 2 per texture coordinate */
    ivec cv, ct;          /* per corner: vertex (0-based, range checked at the end), texture coordinate or -1 */
    ivec written;         /* per corner: the vertex index as written (for messages) */
    ivec written_t;       /* per corner: the texture index as written */
    ivec face_start;      /* per face: its first corner; one more at the end */
    ivec face_line;       /* per face: its line */
    int64_t faces_uv;     /* faces whose corners have texture coordinates */
} obj;

static void obj_free(obj *o)
{
    cs_free(o->v.p), cs_free(o->vt.p), cs_free(o->cv.p), cs_free(o->ct.p), cs_free(o->written.p);
    cs_free(o->written_t.p), cs_free(o->face_start.p), cs_free(o->face_line.p);
}

/* Next token of *s (the line has no white space left but blanks). */
static char *next_token(char **s) { return csi_mesh_read_token(s, " "); }

/* Up to max numbers of the rest of the line into x; the count, or -1 when a token is not a number
 * or there are more. */
static int numbers(char **s, double *x, int max)
{
    int k = 0;
    for (char *t; (t = next_token(s));) {
        if (k == max || !cs_parse_double(t, strlen(t), &x[k])) return -1;
        ++k;
    }
    return k;
}

/* An OBJ index (1-based, or negative counting back from the last of count so far) as 0-based;
 * false when not an integer. Zero, and negative ones before the first, are reported by the
 * caller from *written. */
static bool obj_index(const char *t, size_t n, int64_t count, int64_t *out, int64_t *written)
{
    if (!cs_parse_int64(t, n, -(INT64_C(1) << 62), INT64_C(1) << 62, written)) return false;
    *out = *written > 0 ? *written - 1 : count + *written;
    return true;
}

typedef struct line_ctx {
    const char *src;
    int64_t line;
    cs_error *err;
} line_ctx;

static cs_status nomem(const line_ctx *c)
{
    return cs_error_set(c->err, CS_ERR_NOMEM, "%s: line %lld: out of memory", c->src, (long long)c->line);
}

/* One face corner "v", "v/vt", "v//vn" or "v/vt/vn". */
static cs_status face_corner(obj *o, const line_ctx *c, const char *t, bool *has_vt)
{
    const char *s1 = strchr(t, '/'), *s2 = s1 ? strchr(s1 + 1, '/') : NULL;
    size_t n0 = s1 ? (size_t)(s1 - t) : strlen(t);
    size_t n1 = s1 ? (s2 ? (size_t)(s2 - s1 - 1) : strlen(s1 + 1)) : 0;
    int64_t vi, vw, ti = -1, tw = 0, dummy;
    bool ok = obj_index(t, n0, o->v.n / 3, &vi, &vw);
    if (ok && s1 && n1 > 0) ok = obj_index(s1 + 1, n1, o->vt.n / 2, &ti, &tw);
    if (ok && s1 && n1 == 0 && !s2) ok = false; /* "v/" */
    if (ok && s2) ok = obj_index(s2 + 1, strlen(s2 + 1), 1, &dummy, &dummy); /* the normal: checked, unused */
    if (!ok)
        return cs_error_set(c->err, CS_ERR_PARSE,
                            "%s: line %lld: malformed face corner '%s': expected v, v/vt, v//vn or v/vt/vn with integer indices",
                            c->src, (long long)c->line, t);
    if (vw == 0 || (s1 && n1 > 0 && tw == 0))
        return cs_error_set(c->err, CS_ERR_PARSE, "%s: line %lld: %s index 0 is invalid (OBJ indices start at 1)", c->src,
                            (long long)c->line, vw == 0 ? "face" : "texture coordinate");
    if (vi < 0)
        return cs_error_set(c->err, CS_ERR_PARSE, "%s: line %lld: face index %lld refers to no vertex (%lld vertices so far)",
                            c->src, (long long)c->line, (long long)vw, (long long)(o->v.n / 3));
    if (s1 && n1 > 0 && ti < 0)
        return cs_error_set(c->err, CS_ERR_PARSE,
                            "%s: line %lld: texture coordinate index %lld refers to none (%lld texture coordinates so far)",
                            c->src, (long long)c->line, (long long)tw, (long long)(o->vt.n / 2));
    *has_vt = s1 && n1 > 0;
    if (!ipush(&o->cv, vi) || !ipush(&o->ct, ti) || !ipush(&o->written, vw) || !ipush(&o->written_t, tw))
        return nomem(c);
    return CS_OK;
}

static cs_status face(obj *o, const line_ctx *c, char *s)
{
    int64_t first = o->cv.n, k = 0, with_vt = 0;
    for (char *t; (t = next_token(&s)); ++k) {
        bool has_vt = false;
        cs_status st = face_corner(o, c, t, &has_vt);
        if (st != CS_OK) return st;
        with_vt += has_vt;
    }
    if (k < 3)
        return cs_error_set(c->err, CS_ERR_PARSE, "%s: line %lld: a face needs at least 3 corners (it has %lld)", c->src,
                            (long long)c->line, (long long)k);
    if (with_vt != 0 && with_vt != k)
        return cs_error_set(c->err, CS_ERR_PARSE,
                            "%s: line %lld: face mixes corners with and without texture coordinates", c->src,
                            (long long)c->line);
    o->faces_uv += with_vt != 0;
    if (!ipush(&o->face_start, first) || !ipush(&o->face_line, c->line)) return nomem(c);
    return CS_OK;
}

/* Records that carry nothing for a surface's geometry. */
static const char *const ignored[] = {"vn",  "vp",       "o",         "g",         "s",     "usemtl", "mtllib",
                                      "lod", "maplib",   "usemap",    "shadow_obj", "trace_obj", "bevel", "c_interp",
                                      "d_interp", "mg",  NULL};
/* Free-form geometry statements. */
static const char *const freeform[] = {"cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim",
                                       "hole",   "scrv", "sp",  "end",  "con",  "res",   "ctech", "stech", NULL};

static bool listed(const char *const *list, const char *kw)
{
    for (; *list; ++list)
        if (strcmp(*list, kw) == 0) return true;
    return false;
}

static cs_status record(obj *o, const line_ctx *c, csi_mesh_read *r, char *s)
{
    char *kw = next_token(&s);
    if (!kw || listed(ignored, kw)) return CS_OK;
    if (strcmp(kw, "v") == 0) {
        double x[7], y[3];
        int k = numbers(&s, x, 7);
        if (k != 3 && k != 4 && k != 6 && k != 7)
            return cs_error_set(c->err, CS_ERR_PARSE,
                                "%s: line %lld: malformed vertex: expected 'v x y z' with finite numbers (then an optional "
                                "w or r g b)",
                                c->src, (long long)c->line);
        char place[48];
        snprintf(place, sizeof place, "line %lld", (long long)c->line);
        if (!csi_mesh_read_scale(r, x, y, place)) return c->err ? c->err->status : CS_ERR_PARSE;
        return dpush(&o->v, y, 3) ? CS_OK : nomem(c);
    }
    if (strcmp(kw, "vt") == 0) {
        double x[3] = {0, 0, 0};
        int k = numbers(&s, x, 3);
        if (k < 1)
            return cs_error_set(c->err, CS_ERR_PARSE,
                                "%s: line %lld: malformed texture coordinate: expected 'vt u [v [w]]' with finite numbers",
                                c->src, (long long)c->line);
        return dpush(&o->vt, x, 2) ? CS_OK : nomem(c);
    }
    if (strcmp(kw, "f") == 0) return face(o, c, s);
    if (strcmp(kw, "l") == 0 || strcmp(kw, "p") == 0)
        return cs_error_set(c->err, CS_ERR_PARSE,
                            "%s: line %lld: '%s' records (%s) are not supported: this reader reads surfaces (faces 'f')",
                            c->src, (long long)c->line, kw, kw[0] == 'l' ? "polylines" : "points");
    if (listed(freeform, kw))
        return cs_error_set(c->err, CS_ERR_PARSE,
                            "%s: line %lld: free-form geometry ('%s') is not supported: only polygonal faces", c->src,
                            (long long)c->line, kw);
    return cs_error_set(c->err, CS_ERR_PARSE, "%s: line %lld: unknown record '%.40s'", c->src, (long long)c->line, kw);
}

/* Indices as written within range, and texture coordinates on every face or none. */
static cs_status check_indices(const obj *o, const char *src, cs_error *err)
{
    int64_t nv = o->v.n / 3, nvt = o->vt.n / 2, first_uv = -1, first_plain = -1;
    for (int64_t f = 0, nf = o->face_start.n; f < nf; ++f) {
        int64_t a = o->face_start.p[f], b = f + 1 < nf ? o->face_start.p[f + 1] : o->cv.n;
        long long line = (long long)o->face_line.p[f];
        for (int64_t k = a; k < b; ++k) {
            if (o->cv.p[k] >= nv)
                return cs_error_set(err, CS_ERR_PARSE, "%s: line %lld: face index %lld is out of range (%lld vertices)",
                                    src, line, (long long)o->written.p[k], (long long)nv);
            if (o->ct.p[k] >= nvt)
                return cs_error_set(err, CS_ERR_PARSE,
                                    "%s: line %lld: texture coordinate index %lld is out of range (%lld texture coordinates)",
                                    src, line, (long long)o->written_t.p[k], (long long)nvt);
        }
        if (o->ct.p[a] >= 0 && first_uv < 0) first_uv = line;
        if (o->ct.p[a] < 0 && first_plain < 0) first_plain = line;
    }
    if (first_uv >= 0 && first_plain >= 0)
        return cs_error_set(err, CS_ERR_PARSE,
                            "%s: line %lld: face without texture coordinates, while the face at line %lld has them", src,
                            (long long)first_plain, (long long)first_uv);
    return CS_OK;
}

/* The mesh's vertex of each corner when texture coordinates are per vertex: a file vertex keeps
 * the first texture coordinate it is used with, and gets one copy per other one (a seam). */
static cs_status split_seams(const obj *o, csi_mesh_read *r, int64_t *corner_vertex)
{
    int64_t nv = o->v.n / 3, nc = o->cv.n;
    /* slot_vt: texture coordinate of each mesh vertex (file vertices, then copies); next: the
     * next copy of the same file vertex */
    int64_t *slot_vt = cs_malloc((size_t)(nv + nc) * sizeof *slot_vt), *next = cs_malloc((size_t)(nv + nc) * sizeof *next);
    int64_t *origin = cs_malloc((size_t)(nv + nc) * sizeof *origin);
    if (!slot_vt || !next || !origin) {
        cs_free(slot_vt), cs_free(next), cs_free(origin);
        return cs_error_set(r->err, CS_ERR_NOMEM, "%s: out of memory", r->source);
    }
    for (int64_t i = 0; i < nv; ++i) slot_vt[i] = -1, next[i] = -1, origin[i] = i;
    int64_t n = nv;
    for (int64_t k = 0; k < nc; ++k) {
        int64_t v = o->cv.p[k], t = o->ct.p[k], s = v, last = v;
        if (slot_vt[v] < 0) slot_vt[v] = t;
        for (; s >= 0; last = s, s = next[s]) {
            const double *a = o->vt.p + 2 * slot_vt[s], *b = o->vt.p + 2 * t;
            if (slot_vt[s] == t || (a[0] == b[0] && a[1] == b[1])) break;
        }
        if (s < 0) { /* a new copy */
            s = n++;
            slot_vt[s] = t, next[s] = -1, origin[s] = v, next[last] = s;
        }
        corner_vertex[k] = s;
    }
    cs_status st = CS_OK;
    if (!csi_mesh_read_reserve(r, n, 0, true)) st = r->err ? r->err->status : CS_ERR_NOMEM;
    for (int64_t s = 0; s < n && st == CS_OK; ++s) {
        const double zero[2] = {0, 0}, *uv = slot_vt[s] >= 0 ? o->vt.p + 2 * slot_vt[s] : zero;
        csi_mesh_read_vertex(r, o->v.p + 3 * origin[s], uv); /* reserved: cannot fail */
    }
    cs_free(slot_vt), cs_free(next);
    if (st != CS_OK) cs_free(origin);
    else r->origin = origin;
    return st;
}

/* The faces' fans into r. */
static cs_status build(const obj *o, csi_mesh_read *r)
{
    int64_t nc = o->cv.n, nf = o->face_start.n;
    int64_t *seam = NULL; /* the mesh's vertex of each corner, when the corners have uvs */
    cs_status st = CS_OK;
    if (o->faces_uv > 0) {
        seam = cs_malloc((size_t)nc * sizeof *seam);
        st = seam ? split_seams(o, r, seam) : cs_error_set(r->err, CS_ERR_NOMEM, "%s: out of memory", r->source);
    } else {
        if (!csi_mesh_read_reserve(r, o->v.n / 3, 0, false)) st = r->err ? r->err->status : CS_ERR_NOMEM;
        for (int64_t i = 0; i < o->v.n / 3 && st == CS_OK; ++i) csi_mesh_read_vertex(r, o->v.p + 3 * i, NULL);
    }
    const int64_t *corner = seam ? seam : o->cv.p;
    for (int64_t f = 0; f < nf && st == CS_OK; ++f) {
        int64_t a = o->face_start.p[f], b = f + 1 < nf ? o->face_start.p[f + 1] : nc;
        if (!csi_mesh_read_polygon(r, corner + a, b - a, o->face_line.p[f])) st = r->err ? r->err->status : CS_ERR_NOMEM;
    }
    cs_free(seam);
    return st;
}

cs_trimesh *cs_trimesh_parse_obj_text(const char *text, const char *source, const cs_trimesh_read_def *opts,
                                      cs_error *err)
{
    CS_ASSERT(text);
    csi_mesh_read r;
    if (csi_mesh_read_init(&r, source, opts, "line", 1, err) != CS_OK) return NULL;
    size_t n = strlen(text);
    char *buf = cs_malloc(n + 1);
    if (!buf) {
        cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", r.source);
        return NULL;
    }
    memcpy(buf, text, n + 1);
    obj o = {0};
    line_ctx c = {r.source, 0, err};
    cs_status st = CS_OK;
    for (char *line = buf; line && st == CS_OK;) {
        char *next = strchr(line, '\n');
        if (next) *next++ = '\0';
        ++c.line;
        line[strcspn(line, "#")] = '\0';
        for (char *p = line; *p; ++p)
            if (*p == '\t' || *p == '\r' || *p == '\f' || *p == '\v') *p = ' ';
        st = record(&o, &c, &r, line);
        line = next;
    }
    cs_free(buf);
    if (st == CS_OK) st = check_indices(&o, r.source, err);
    if (st == CS_OK) st = build(&o, &r);
    obj_free(&o);
    if (st != CS_OK) {
        csi_mesh_read_free(&r);
        return NULL;
    }
    return csi_mesh_read_finish(&r);
}
