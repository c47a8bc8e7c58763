/* PLY surfaces into triangle meshes: the header, then ascii or binary (either byte order)
 * records; vertex coordinates and texture coordinates, face index lists as fans, everything else
 * skipped (design note in cshell/trimesh_format.h). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "io/trimesh_read.h"

typedef enum ptype { T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 } ptype;

static const struct {
    const char *name;
    ptype type;
} type_names[] = {{"char", T_I8},     {"int8", T_I8},     {"uchar", T_U8},   {"uint8", T_U8},    {"short", T_I16},
                  {"int16", T_I16},   {"ushort", T_U16},  {"uint16", T_U16}, {"int", T_I32},     {"int32", T_I32},
                  {"uint", T_U32},    {"uint32", T_U32},  {"float", T_F32},  {"float32", T_F32}, {"double", T_F64},
                  {"float64", T_F64}};

static int type_size(ptype t) { return t <= T_U8 ? 1 : (t <= T_U16 ? 2 : (t <= T_F32 ? 4 : 8)); }
static bool is_int(ptype t) { return t < T_F32; }

/* What a property means to the reader. */
enum { R_SKIP, R_X, R_Y, R_Z, R_U, R_V, R_INDICES };

typedef struct prop {
    const char *name;
    ptype type, count_type; /* count_type: lists only */
    bool list;
    int role;
} prop;

typedef struct element {
    const char *name;
    int64_t count, line;
    prop *props;
    int nprops, cap;
    int kind; /* 0 other, 1 vertex, 2 face */
} element;

typedef struct ply {
    csi_mesh_read *r;
    const uint8_t *data;
    size_t size, body; /* body: offset of the first byte after the header */
    char *header;      /* a NUL-terminated copy of the header, tokenized in place */
    element *el;
    int nel, cap;
    int format; /* 0 ascii, 1 little endian, 2 big endian */
    bool uv;
    int64_t line; /* current line (header and ascii body) */
    int64_t *corner;
    int64_t cap_corner;
} ply;

static void ply_free(ply *p)
{
    for (int i = 0; i < p->nel; ++i) cs_free(p->el[i].props);
    cs_free(p->el), cs_free(p->header), cs_free(p->corner);
}

#define SRC (p->r->source)
#define ERR (p->r->err)

static cs_status nomem(ply *p) { return cs_error_set(ERR, CS_ERR_NOMEM, "%s: out of memory", SRC); }

/* ---- header ----------------------------------------------------------------------------- */

static char *next_token(char **s) { return csi_mesh_read_token(s, " \t\r"); }

static bool parse_type(const char *t, ptype *out)
{
    for (size_t i = 0; t && i < sizeof type_names / sizeof type_names[0]; ++i)
        if (strcmp(t, type_names[i].name) == 0) return *out = type_names[i].type, true;
    return false;
}

static cs_status header_error(ply *p, const char *what, const char *tok)
{
    return cs_error_set(ERR, CS_ERR_PARSE, "%s: line %lld: %s%s%.40s%s", SRC, (long long)p->line, what,
                        tok ? " '" : "", tok ? tok : "", tok ? "'" : "");
}

static cs_status add_element(ply *p, char *s)
{
    char *name = next_token(&s), *count = next_token(&s);
    int64_t n;
    if (!name || !count || next_token(&s) || !cs_parse_int64(count, strlen(count), 0, INT64_C(1) << 62, &n))
        return header_error(p, "malformed element: expected 'element NAME COUNT'", NULL);
    for (int i = 0; i < p->nel; ++i)
        if (strcmp(p->el[i].name, name) == 0) return header_error(p, "element defined twice:", name);
    if (p->nel == p->cap) {
        int c = p->cap ? 2 * p->cap : 4;
        element *e = cs_realloc(p->el, (size_t)c * sizeof *e);
        if (!e) return nomem(p);
        p->el = e, p->cap = c;
    }
    int kind = strcmp(name, "vertex") == 0 ? 1 : (strcmp(name, "face") == 0 ? 2 : 0);
    p->el[p->nel++] = (element){.name = name, .count = n, .line = p->line, .kind = kind};
    return CS_OK;
}

static cs_status add_property(ply *p, char *s)
{
    if (p->nel == 0) return header_error(p, "property before any element", NULL);
    element *e = &p->el[p->nel - 1];
    prop q = {.role = R_SKIP};
    char *t = next_token(&s);
    if (t && strcmp(t, "list") == 0) {
        q.list = true;
        if (!parse_type(next_token(&s), &q.count_type) || !is_int(q.count_type))
            return header_error(p, "malformed list property: expected 'property list COUNT_TYPE TYPE NAME' with an integer count type", NULL);
        t = next_token(&s);
    }
    if (!parse_type(t, &q.type)) return header_error(p, "unknown property type", t);
    q.name = next_token(&s);
    if (!q.name || next_token(&s)) return header_error(p, "malformed property: expected 'property TYPE NAME'", NULL);
    for (int i = 0; i < e->nprops; ++i)
        if (strcmp(e->props[i].name, q.name) == 0) return header_error(p, "property defined twice:", q.name);
    if (e->kind == 1) {
        static const char *const roles[][2] = {{"x", NULL}, {"y", NULL}, {"z", NULL},
                                               {"u", "s"},  {"v", "t"}};
        static const char *const long_roles[][2] = {{"texture_u", "texture_s"}, {"texture_v", "texture_t"}};
        for (int k = 0; k < 5; ++k)
            if (strcmp(q.name, roles[k][0]) == 0 || (roles[k][1] && strcmp(q.name, roles[k][1]) == 0)) q.role = R_X + k;
        for (int k = 0; k < 2; ++k)
            if (strcmp(q.name, long_roles[k][0]) == 0 || strcmp(q.name, long_roles[k][1]) == 0) q.role = R_U + k;
        if (q.role != R_SKIP && q.list) return header_error(p, "vertex property must not be a list:", q.name);
        for (int i = 0; i < e->nprops && q.role != R_SKIP; ++i)
            if (e->props[i].role == q.role)
                return header_error(p, "two vertex properties give the same coordinate:", q.name);
    }
    if (e->kind == 2 && (strcmp(q.name, "vertex_indices") == 0 || strcmp(q.name, "vertex_index") == 0)) {
        if (!q.list || !is_int(q.type)) return header_error(p, "face property must be a list of integers:", q.name);
        for (int i = 0; i < e->nprops; ++i)
            if (e->props[i].role == R_INDICES) return header_error(p, "two face index lists:", q.name);
        q.role = R_INDICES;
    }
    if (e->nprops == e->cap) {
        int c = e->cap ? 2 * e->cap : 8;
        prop *n = cs_realloc(e->props, (size_t)c * sizeof *n);
        if (!n) return nomem(p);
        e->props = n, e->cap = c;
    }
    e->props[e->nprops++] = q;
    return CS_OK;
}

/* Fewest bytes a record of e takes: binary sizes (a list at least its count), or in ascii one
 * character and one separator per value. */
static int64_t min_record(const ply *p, const element *e)
{
    int64_t m = 0;
    for (int i = 0; i < e->nprops; ++i)
        m += p->format == 0 ? 2 : type_size(e->props[i].list ? e->props[i].count_type : e->props[i].type);
    return m;
}

/* Every element has properties, vertex and face have what a mesh needs, and the counts fit in
 * the data (so that nothing larger than the file is allocated). */
static cs_status check_header(ply *p)
{
    const element *v = NULL, *f = NULL;
    int64_t room = (int64_t)(p->size - p->body) + (p->format == 0), need = 0;
    for (int i = 0; i < p->nel; ++i) {
        const element *e = &p->el[i];
        if (e->kind == 1) v = e;
        if (e->kind == 2) f = e;
        if (e->nprops == 0)
            return cs_error_set(ERR, CS_ERR_PARSE, "%s: line %lld: element '%.40s' has no properties", SRC,
                                (long long)e->line, e->name);
        int64_t m = min_record(p, e);
        if (e->count > (room - need) / m)
            return cs_error_set(ERR, CS_ERR_PARSE,
                                "%s: line %lld: %lld '%.40s' elements do not fit in the %lld bytes of data after the header",
                                SRC, (long long)e->line, (long long)e->count, e->name, (long long)(p->size - p->body));
        need += e->count * m;
    }
    if (!v) return cs_error_set(ERR, CS_ERR_PARSE, "%s: no 'vertex' element", SRC);
    if (!f) return cs_error_set(ERR, CS_ERR_PARSE, "%s: no 'face' element (not a surface)", SRC);
    bool has[R_INDICES + 1] = {false};
    for (int i = 0; i < v->nprops; ++i) has[v->props[i].role] = true;
    for (int i = 0; i < f->nprops; ++i) has[f->props[i].role] = true;
    if (!has[R_X] || !has[R_Y] || !has[R_Z])
        return cs_error_set(ERR, CS_ERR_PARSE, "%s: line %lld: element 'vertex' needs properties x, y and z", SRC,
                            (long long)v->line);
    if (has[R_U] != has[R_V])
        return cs_error_set(ERR, CS_ERR_PARSE, "%s: line %lld: element 'vertex' has only one texture coordinate (needs u v or s t)",
                            SRC, (long long)v->line);
    if (!has[R_INDICES])
        return cs_error_set(ERR, CS_ERR_PARSE, "%s: line %lld: element 'face' needs the list 'vertex_indices'", SRC,
                            (long long)f->line);
    p->uv = has[R_U];
    return CS_OK;
}

static cs_status read_header(ply *p)
{
    const char *d = (const char *)p->data;
    if (p->size < 4 || memcmp(d, "ply", 3) != 0 || (d[3] != '\n' && !(d[3] == '\r' && p->size > 4 && d[4] == '\n')))
        return cs_error_set(ERR, CS_ERR_PARSE, "%s: not a PLY file (it does not start with a line 'ply')", SRC);
    /* the header ends after the line "end_header" */
    size_t end = 0;
    for (size_t i = 0; i < p->size && !end; ++i) {
        if (p->data[i] == '\0') break;
        if (p->data[i] == '\n' && i + 1 < p->size && p->size - (i + 1) >= 11 && memcmp(d + i + 1, "end_header", 10) == 0) {
            size_t j = i + 11;
            if (j < p->size && d[j] == '\r') ++j;
            if (j < p->size && d[j] == '\n') end = j + 1;
            else if (j == p->size) end = j;
        }
    }
    if (!end) return cs_error_set(ERR, CS_ERR_PARSE, "%s: the header has no line 'end_header'", SRC);
    p->body = end;
    p->header = cs_malloc(end + 1);
    if (!p->header) return nomem(p);
    memcpy(p->header, d, end);
    p->header[end] = '\0';
    bool format = false;
    cs_status st = CS_OK;
    p->line = 0;
    for (char *line = p->header; line && st == CS_OK;) {
        char *next = strchr(line, '\n');
        if (next) *next++ = '\0';
        if (next && !*next) next = NULL; /* the header ends with its line break */
        ++p->line;
        char *s = line, *kw = next_token(&s);
        if (p->line == 1 || !kw || strcmp(kw, "comment") == 0 || strcmp(kw, "obj_info") == 0) {
        } else if (strcmp(kw, "format") == 0) {
            char *f = next_token(&s), *ver = next_token(&s);
            static const char *const names[] = {"ascii", "binary_little_endian", "binary_big_endian"};
            p->format = -1;
            for (int k = 0; k < 3 && f; ++k)
                if (strcmp(f, names[k]) == 0) p->format = k;
            if (format) st = header_error(p, "a second format line", NULL);
            else if (p->format < 0 || !ver || strcmp(ver, "1.0") != 0 || next_token(&s))
                st = header_error(p, "unsupported format (expected ascii, binary_little_endian or binary_big_endian 1.0)", NULL);
            else if (p->nel > 0) st = header_error(p, "the format line must come before the elements", NULL);
            format = true;
        } else if (strcmp(kw, "element") == 0) st = format ? add_element(p, s) : header_error(p, "element before the format line", NULL);
        else if (strcmp(kw, "property") == 0) st = add_property(p, s);
        else if (strcmp(kw, "end_header") == 0) {
        } else st = header_error(p, "unknown header line", kw);
        line = next;
    }
    if (st == CS_OK && !format) st = cs_error_set(ERR, CS_ERR_PARSE, "%s: the header has no format line", SRC);
    return st == CS_OK ? check_header(p) : st;
}

/* ---- records ---------------------------------------------------------------------------- */

/* The place of the record being read, for messages. */
typedef struct place {
    const element *e;
    int64_t index;
    char text[64];
} place;

static const char *place_text(const ply *p, place *w)
{
    if (p->format == 0) snprintf(w->text, sizeof w->text, "line %lld", (long long)p->line);
    else snprintf(w->text, sizeof w->text, "%.20s %lld", w->e->name, (long long)w->index);
    return w->text;
}

/* A cursor over the ascii body: one record per line. */
typedef struct cursor {
    const uint8_t *at, *end;
    char *line; /* ascii: the current line's copy */
    size_t cap;
    char *rest;
} cursor;

/* Binary: one value of type t at the cursor, as a double (integers exactly up to 2^53). */
static bool bin_value(ply *p, cursor *c, ptype t, double *out)
{
    int n = type_size(t);
    if (c->end - c->at < n) return false;
    uint8_t b[8];
    for (int i = 0; i < n; ++i) b[i] = c->at[p->format == 2 ? n - 1 - i : i]; /* little endian in b */
    c->at += n;
    uint64_t u = 0;
    for (int i = n - 1; i >= 0; --i) u = u << 8 | b[i];
    switch (t) {
    case T_I8: *out = (int8_t)u; break;
    case T_U8: *out = (uint8_t)u; break;
    case T_I16: *out = (int16_t)u; break;
    case T_U16: *out = (uint16_t)u; break;
    case T_I32: *out = (int32_t)u; break;
    case T_U32: *out = (uint32_t)u; break;
    case T_F32: {
        uint32_t w = (uint32_t)u;
        float f;
        memcpy(&f, &w, sizeof f);
        *out = f;
        break;
    }
    case T_F64: memcpy(out, &u, sizeof *out); break;
    }
    return true;
}

/* Ascii: the next value of the line as type t (integers in the type's range). */
static bool text_value(cursor *c, ptype t, double *out)
{
    char *tok = next_token(&c->rest);
    if (!tok) return false;
    size_t n = strlen(tok);
    if (!is_int(t)) return cs_parse_double(tok, n, out);
    static const int64_t lo[] = {-128, 0, -32768, 0, INT32_MIN, 0}, hi[] = {127, 255, 32767, 65535, INT32_MAX, UINT32_MAX};
    int64_t v;
    if (!cs_parse_int64(tok, n, lo[t], hi[t], &v)) return false;
    *out = (double)v;
    return true;
}

/* Ascii: load the next non-blank line into the cursor; false at the end of the data. */
static bool text_line(ply *p, cursor *c, bool *oom)
{
    while (c->at < c->end) {
        const uint8_t *nl = memchr(c->at, '\n', (size_t)(c->end - c->at));
        size_t n = nl ? (size_t)(nl - c->at) : (size_t)(c->end - c->at);
        ++p->line;
        if (n + 1 > c->cap) {
            char *b = cs_realloc(c->line, n + 1);
            if (!b) return *oom = true, false;
            c->line = b, c->cap = n + 1;
        }
        memcpy(c->line, c->at, n);
        c->line[n] = '\0';
        for (char *q = c->line; q < c->line + n; ++q)
            if (*q == '\0' || *q == '\f' || *q == '\v') *q = '\x01'; /* not a blank: a bad token */
        c->at += n + (nl != NULL);
        c->rest = c->line;
        if (c->line[strspn(c->line, " \t\r")] != '\0') return true;
    }
    return false;
}

static bool value(ply *p, cursor *c, ptype t, double *out) { return p->format == 0 ? text_value(c, t, out) : bin_value(p, c, t, out); }

static cs_status bad_record(ply *p, place *w, const char *what)
{
    return cs_error_set(ERR, CS_ERR_PARSE, "%s: %s: %s", SRC, place_text(p, w), what);
}

/* One record of element e: vertex coordinates into the mesh, face lists as fans, the rest skipped. */
static cs_status record(ply *p, cursor *c, place *w)
{
    const element *e = w->e;
    double x[3] = {0, 0, 0}, uv[2] = {0, 0}, v;
    int64_t corners = -1; /* of the face's index list */
    for (int i = 0; i < e->nprops; ++i) {
        const prop *q = &e->props[i];
        if (!q->list) {
            if (!value(p, c, q->type, &v)) return bad_record(p, w, p->format ? "unexpected end of the data" : "malformed or missing value");
            if (q->role >= R_X && q->role <= R_Z) x[q->role - R_X] = v;
            if (q->role == R_U || q->role == R_V) uv[q->role - R_U] = v;
            continue;
        }
        double cnt;
        if (!value(p, c, q->count_type, &cnt) || cnt < 0)
            return bad_record(p, w, p->format ? "unexpected end of the data" : "malformed or missing list count");
        int64_t n = (int64_t)cnt;
        /* the list's items must be in the data before room is made for them */
        int64_t left = p->format == 0 ? (int64_t)strlen(c->rest) : (int64_t)(c->end - c->at);
        int64_t per = p->format == 0 ? 2 : type_size(q->type);
        if (n > left / per + 1) return bad_record(p, w, "list count beyond the end of the data");
        if (q->role == R_INDICES) {
            if (n < 3) {
                char msg[64];
                snprintf(msg, sizeof msg, "a face needs at least 3 corners (it has %lld)", (long long)n);
                return bad_record(p, w, msg);
            }
            if (n > p->cap_corner) {
                int64_t *cn = cs_realloc(p->corner, (size_t)n * sizeof *cn);
                if (!cn) return nomem(p);
                p->corner = cn, p->cap_corner = n;
            }
            corners = n;
        }
        for (int64_t k = 0; k < n; ++k) {
            if (!value(p, c, q->type, &v)) return bad_record(p, w, p->format ? "unexpected end of the data" : "malformed or missing list item");
            if (q->role == R_INDICES) p->corner[k] = (int64_t)v;
        }
    }
    if (p->format == 0 && next_token(&c->rest)) return bad_record(p, w, "more values than the element's properties");
    if (e->kind == 1) {
        double y[3];
        if (!csi_mesh_read_scale(p->r, x, y, place_text(p, w))) return ERR ? ERR->status : CS_ERR_PARSE;
        if (!csi_mesh_read_vertex(p->r, y, p->uv ? uv : NULL)) return ERR ? ERR->status : CS_ERR_NOMEM;
    }
    if (corners >= 0) {
        int64_t where = p->format == 0 ? p->line : w->index;
        if (!csi_mesh_read_polygon(p->r, p->corner, corners, where)) return ERR ? ERR->status : CS_ERR_NOMEM;
    }
    return CS_OK;
}

static cs_status read_body(ply *p)
{
    cursor c = {.at = p->data + p->body, .end = p->data + p->size};
    cs_status st = CS_OK;
    bool oom = false;
    for (int i = 0; i < p->nel && st == CS_OK; ++i) {
        place w = {.e = &p->el[i]};
        for (w.index = 0; w.index < p->el[i].count && st == CS_OK; ++w.index) {
            if (p->format == 0 && !text_line(p, &c, &oom)) {
                st = oom ? nomem(p)
                         : cs_error_set(ERR, CS_ERR_PARSE, "%s: the data ends before %.40s %lld of %lld", SRC,
                                        p->el[i].name, (long long)w.index, (long long)p->el[i].count);
                break;
            }
            st = record(p, &c, &w);
        }
    }
    if (st == CS_OK && p->format == 0 && text_line(p, &c, &oom))
        st = cs_error_set(ERR, CS_ERR_PARSE, "%s: line %lld: data after the last element", SRC, (long long)p->line);
    else if (st == CS_OK && oom) st = nomem(p);
    else if (st == CS_OK && p->format != 0 && c.at != c.end)
        st = cs_error_set(ERR, CS_ERR_PARSE, "%s: %lld bytes of data after the last element", SRC, (long long)(c.end - c.at));
    cs_free(c.line);
    return st;
}

cs_trimesh *cs_trimesh_parse_ply_buffer(const void *data, size_t size, const char *source,
                                        const cs_trimesh_read_def *opts, cs_error *err)
{
    CS_ASSERT(data || size == 0);
    csi_mesh_read r;
    if (csi_mesh_read_init(&r, source, opts, "line", 0, err) != CS_OK) return NULL;
    ply p = {.r = &r, .data = data, .size = size};
    cs_status st = read_header(&p);
    if (st == CS_OK) {
        r.where_kind = p.format == 0 ? "line" : "face";
        const element *v = NULL, *f = NULL;
        for (int i = 0; i < p.nel; ++i) {
            if (p.el[i].kind == 1) v = &p.el[i];
            if (p.el[i].kind == 2) f = &p.el[i];
        }
        /* each face is one triangle at least; polygons grow the room */
        if (!csi_mesh_read_reserve(&r, v->count, f->count, p.uv)) st = err ? err->status : CS_ERR_NOMEM;
    }
    if (st == CS_OK) st = read_body(&p);
    ply_free(&p);
    if (st != CS_OK) {
        csi_mesh_read_free(&r);
        return NULL;
    }
    return csi_mesh_read_finish(&r);
}
