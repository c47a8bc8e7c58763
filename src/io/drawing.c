/* Drawings read as polylines: DXF entities and SVG paths (design note in include/cshell/drawing.h). */
#include <ctype.h>
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cshell/drawing.h"
#include "cshell/io.h"

void cs_drawing_free(cs_drawing *d)
{
    if (!d) return;
    for (int64_t c = 0; c < d->ncurves; ++c) cs_free(d->curves[c].xy);
    cs_free(d->curves);
    memset(d, 0, sizeof *d);
}

typedef struct dr_build {
    cs_drawing *d;
    int64_t cap, total;
    cs_drawing_curve *cur; /* the curve being filled */
    int64_t ccap;
} dr_build;

static cs_status dr_begin(dr_build *b, const char *what, int64_t line, cs_error *err)
{
    if (b->d->ncurves >= CS_DRAWING_MAX_CURVES)
        return cs_error_set(err, CS_ERR_INVALID, "line %" PRId64 ": more than %d curves", line, CS_DRAWING_MAX_CURVES);
    if (b->d->ncurves == b->cap) {
        int64_t cap = b->cap ? 2 * b->cap : 16;
        cs_drawing_curve *c = cs_realloc(b->d->curves, sizeof *c * (size_t)cap);
        if (!c) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        b->d->curves = c, b->cap = cap;
    }
    b->cur = &b->d->curves[b->d->ncurves++];
    memset(b->cur, 0, sizeof *b->cur);
    snprintf(b->cur->what, sizeof b->cur->what, "%s at line %" PRId64, what, line);
    b->ccap = 0;
    return CS_OK;
}

static cs_status dr_point(dr_build *b, double x, double y, const char *source, cs_error *err)
{
    cs_drawing_curve *c = b->cur;
    if (!c) return cs_error_set(err, CS_ERR_PARSE, "%s: a point before any curve", source);
    if (!isfinite(x) || !isfinite(y))
        return cs_error_set(err, CS_ERR_PARSE, "%s: %s: a point is not finite", source, c->what);
    if (++b->total > CS_DRAWING_MAX_POINTS)
        return cs_error_set(err, CS_ERR_INVALID, "%s: more than %d points", source, CS_DRAWING_MAX_POINTS);
    if (c->npoints == b->ccap) {
        int64_t cap = b->ccap ? 2 * b->ccap : 8;
        double *xy = cs_realloc(c->xy, sizeof(double) * 2 * (size_t)cap);
        if (!xy) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
        c->xy = xy, b->ccap = cap;
    }
    c->xy[2 * c->npoints] = x, c->xy[2 * c->npoints + 1] = y;
    ++c->npoints;
    return CS_OK;
}

/* Drop curves of fewer than two distinct points, scale (and flip y) the rest. */
static cs_status dr_finish(cs_drawing *d, double scale, double ysign, const char *source, cs_error *err)
{
    int64_t m = 0;
    for (int64_t c = 0; c < d->ncurves; ++c) {
        cs_drawing_curve *cv = &d->curves[c];
        int64_t n = 0;
        for (int64_t i = 0; i < cv->npoints; ++i) { /* repeated points out */
            double x = scale * cv->xy[2 * i], y = ysign * scale * cv->xy[2 * i + 1];
            if (n > 0 && x == cv->xy[2 * n - 2] && y == cv->xy[2 * n - 1]) continue;
            cv->xy[2 * n] = x, cv->xy[2 * n + 1] = y, ++n;
        }
        cv->npoints = n;
        if (n >= 2) d->curves[m++] = *cv;
        else cs_free(cv->xy);
    }
    d->ncurves = m;
    if (m == 0) return cs_error_set(err, CS_ERR_INVALID, "%s: the drawing has no curves", source);
    return CS_OK;
}

/* ---------------------------------------------------------------------------------- */
/* DXF: group code / value line pairs */

typedef struct dxf_ent {
    char type[16];
    int64_t line;
    double v[8]; /* 10 20 11 21 40 50 51, flags 70 */
    bool has[8];
} dxf_ent;

static int dxf_slot(int code)
{
    switch (code) {
    case 10: return 0;
    case 20: return 1;
    case 11: return 2;
    case 21: return 3;
    case 40: return 4;
    case 50: return 5;
    case 51: return 6;
    case 70: return 7;
    default: return -1;
    }
}

/* An ARC from its centre, radius and angles (degrees, counter-clockwise), every 2 degrees at most. */
static cs_status dxf_arc(dr_build *b, const dxf_ent *e, const char *source, cs_error *err)
{
    double r = e->v[4], a0 = e->v[5], a1 = e->v[6];
    if (!(r > 0) || !isfinite(r) || !isfinite(a0) || !isfinite(a1))
        return cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": ARC needs a radius > 0 and finite angles", source, e->line);
    double sweep = fmod(a1 - a0, 360);
    if (sweep <= 0) sweep += 360;
    int64_t n = (int64_t)ceil(sweep / 2);
    cs_status st = dr_begin(b, "ARC", e->line, err);
    for (int64_t i = 0; i <= n && st == CS_OK; ++i) {
        double a = (a0 + sweep * (double)i / (double)n) * CS_PI / 180;
        st = dr_point(b, e->v[0] + r * cos(a), e->v[1] + r * sin(a), source, err);
    }
    return st;
}

/* The end of an entity: LINE and ARC become curves; a closed LWPOLYLINE/POLYLINE gets its first point again. */
static cs_status dxf_end(dr_build *b, const dxf_ent *e, bool *in_poly, const char *source, cs_error *err)
{
    cs_status st = CS_OK;
    if (!strcmp(e->type, "LINE")) {
        for (int k = 0; k < 4; ++k)
            if (!e->has[k]) return cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": LINE without both points", source, e->line);
        st = dr_begin(b, "LINE", e->line, err);
        if (st == CS_OK) st = dr_point(b, e->v[0], e->v[1], source, err);
        if (st == CS_OK) st = dr_point(b, e->v[2], e->v[3], source, err);
    } else if (!strcmp(e->type, "ARC")) {
        st = dxf_arc(b, e, source, err);
    } else if (!strcmp(e->type, "VERTEX") && *in_poly && e->has[0] && e->has[1]) {
        st = dr_point(b, e->v[0], e->v[1], source, err);
    }
    bool closed = e->has[7] && ((int64_t)e->v[7] & 1);
    if (st == CS_OK && closed && b->cur && b->cur->npoints > 0 && (!strcmp(e->type, "LWPOLYLINE")))
        st = dr_point(b, b->cur->xy[0], b->cur->xy[1], source, err);
    return st;
}

cs_status cs_drawing_parse_dxf(const char *text, const char *source, cs_drawing *out, cs_error *err)
{
    memset(out, 0, sizeof *out);
    dr_build b = {out, 0, 0, NULL, 0};
    const char *p = text;
    int64_t line = 0, units = 4;
    char section[32] = "", value[256];
    bool expect_name = false, in_poly = false, poly_closed = false, want_units = false;
    dxf_ent e = {.type = ""};
    cs_status st = CS_OK;
    while (*p && st == CS_OK) {
        /* the group code line, then its value line */
        char codebuf[32];
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        ++line;
        if (n >= sizeof codebuf) n = sizeof codebuf - 1;
        memcpy(codebuf, p, n), codebuf[n] = 0;
        p = nl ? nl + 1 : p + strlen(p);
        char *end;
        errno = 0;
        long code = strtol(codebuf, &end, 10);
        while (*end == ' ' || *end == '\t' || *end == '\r') ++end;
        if (end == codebuf || *end || errno) {
            st = cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": '%.20s' is not a group code", source, line, codebuf);
            break;
        }
        if (!*p && !nl) break;
        nl = strchr(p, '\n');
        n = nl ? (size_t)(nl - p) : strlen(p);
        ++line;
        size_t m = n < sizeof value - 1 ? n : sizeof value - 1;
        memcpy(value, p, m), value[m] = 0;
        p = nl ? nl + 1 : p + strlen(p);
        char *v = value;
        while (*v == ' ' || *v == '\t') ++v;
        for (size_t k = strlen(v); k > 0 && (v[k - 1] == '\r' || v[k - 1] == ' '); --k) v[k - 1] = 0;
        if (code == 0) {
            if (!strcmp(section, "ENTITIES") && e.type[0]) st = dxf_end(&b, &e, &in_poly, source, err);
            if (st != CS_OK) break;
            if (!strcmp(e.type, "POLYLINE") && e.has[7] && ((int64_t)e.v[7] & 1)) poly_closed = true;
            memset(&e, 0, sizeof e);
            snprintf(e.type, sizeof e.type, "%.15s", v);
            e.line = line;
            expect_name = !strcmp(v, "SECTION"); /* the name must follow SECTION at once */
            if (!strcmp(v, "ENDSEC")) section[0] = 0;
            if (!strcmp(section, "ENTITIES")) {
                if (!strcmp(v, "SEQEND") && in_poly) {
                    if (poly_closed && b.cur->npoints > 0) st = dr_point(&b, b.cur->xy[0], b.cur->xy[1], source, err);
                    in_poly = poly_closed = false;
                } else if (!strcmp(v, "POLYLINE")) {
                    st = dr_begin(&b, "POLYLINE", line, err), in_poly = true, poly_closed = false;
                } else if (!strcmp(v, "LWPOLYLINE")) {
                    st = dr_begin(&b, "LWPOLYLINE", line, err);
                } else if (strcmp(v, "VERTEX")) {
                    in_poly = false;
                }
            }
            continue;
        }
        if (code == 2 && expect_name) {
            snprintf(section, sizeof section, "%.31s", v);
            expect_name = false;
            continue;
        }
        if (!strcmp(section, "HEADER")) {
            if (code == 9) want_units = !strcmp(v, "$INSUNITS");
            else if (code == 70 && want_units) units = strtol(v, NULL, 10), want_units = false;
            continue;
        }
        if (strcmp(section, "ENTITIES")) continue;
        int slot = code >= 0 && code < 1100 ? dxf_slot((int)code) : -1; /* DXF codes are 0..1071 */
        if (slot < 0) continue;
        double x = strtod(v, &end);
        if (end == v || *end) {
            st = cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": group code %ld: '%.20s' is not a number", source,
                              line, code, v);
            break;
        }
        if (slot == 7 && !(x >= 0 && x <= 65535 && x == floor(x))) { /* flags: a 16-bit integer */
            st = cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": group code 70: flags '%.20s' are not an integer in [0, 65535]",
                              source, line, v);
            break;
        }
        if (!strcmp(e.type, "LWPOLYLINE") && (slot == 0 || slot == 1)) { /* repeated pairs */
            if (slot == 0) e.v[0] = x, e.has[0] = true;
            else if (e.has[0]) st = dr_point(&b, e.v[0], x, source, err), e.has[0] = false;
            continue;
        }
        e.v[slot] = x, e.has[slot] = true;
    }
    if (st == CS_OK && !strcmp(section, "ENTITIES") && e.type[0]) st = dxf_end(&b, &e, &in_poly, source, err);
    double scale = units == 6 ? 1 : units == 5 ? 1e-2 : 1e-3;
    if (st == CS_OK) st = dr_finish(out, scale, 1, source, err);
    if (st != CS_OK) cs_drawing_free(out);
    return st;
}

/* ---------------------------------------------------------------------------------- */
/* SVG: <path d>, <polyline points>, <polygon points> */

/* The value of attribute name in the tag [tag, end) (a copy; NULL if absent or out of memory). */
static char *svg_attr(const char *tag, const char *end, const char *name)
{
    size_t n = strlen(name);
    for (const char *s = tag; s + n + 2 < end; ++s) {
        if ((s[-1] != ' ' && s[-1] != '\n' && s[-1] != '\t' && s[-1] != '\r') || strncmp(s, name, n)) continue;
        const char *q = s + n;
        while (q < end && isspace((unsigned char)*q)) ++q;
        if (q >= end || *q != '=') continue;
        ++q;
        while (q < end && isspace((unsigned char)*q)) ++q;
        if (q >= end || (*q != '"' && *q != '\'')) continue;
        const char *close = memchr(q + 1, *q, (size_t)(end - q - 1));
        if (!close) return NULL;
        size_t len = (size_t)(close - q - 1);
        char *v = cs_malloc(len + 1);
        if (!v) return NULL;
        memcpy(v, q + 1, len), v[len] = 0;
        return v;
    }
    return NULL;
}

/* The next number of s at *p (separators skipped); false when there is none. */
static bool svg_number(const char **p, double *x)
{
    const char *s = *p;
    while (*s && (isspace((unsigned char)*s) || *s == ',')) ++s;
    if (!*s || !(isdigit((unsigned char)*s) || *s == '-' || *s == '+' || *s == '.')) return false;
    char *end;
    *x = strtod(s, &end);
    if (end == s) return false;
    *p = end;
    return true;
}

static cs_status svg_path(dr_build *b, const char *d, int64_t line, const char *source, cs_error *err)
{
    const char *p = d;
    char cmd = 0;
    double cx = 0, cy = 0, sx = 0, sy = 0;
    cs_status st = CS_OK;
    bool open = false;
    while (st == CS_OK) {
        while (*p && (isspace((unsigned char)*p) || *p == ',')) ++p;
        if (!*p) break;
        if (isalpha((unsigned char)*p)) cmd = *p++;
        else if (!cmd) return cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": a path starts with a number", source, line);
        bool rel = islower((unsigned char)cmd);
        double a[6];
        switch (toupper((unsigned char)cmd)) {
        case 'M':
            if (!svg_number(&p, &a[0]) || !svg_number(&p, &a[1])) goto bad;
            cx = rel ? cx + a[0] : a[0], cy = rel ? cy + a[1] : a[1], sx = cx, sy = cy;
            st = dr_begin(b, "path", line, err);
            if (st == CS_OK) st = dr_point(b, cx, cy, source, err);
            open = true;
            cmd = rel ? 'l' : 'L';
            break;
        case 'L':
        case 'H':
        case 'V': {
            char u = (char)toupper((unsigned char)cmd);
            if (!svg_number(&p, &a[0]) || (u == 'L' && !svg_number(&p, &a[1]))) goto bad;
            if (!open) goto bad;
            if (u == 'L') cx = rel ? cx + a[0] : a[0], cy = rel ? cy + a[1] : a[1];
            else if (u == 'H') cx = rel ? cx + a[0] : a[0];
            else cy = rel ? cy + a[0] : a[0];
            st = dr_point(b, cx, cy, source, err);
            break;
        }
        case 'C': {
            for (int k = 0; k < 6; ++k)
                if (!svg_number(&p, &a[k])) goto bad;
            if (!open) goto bad;
            if (rel)
                for (int k = 0; k < 6; ++k) a[k] += k % 2 ? cy : cx;
            for (int i = 1; i <= 16 && st == CS_OK; ++i) {
                double t = i / 16.0, u = 1 - t;
                double x = u * u * u * cx + 3 * u * u * t * a[0] + 3 * u * t * t * a[2] + t * t * t * a[4];
                double y = u * u * u * cy + 3 * u * u * t * a[1] + 3 * u * t * t * a[3] + t * t * t * a[5];
                st = dr_point(b, x, y, source, err);
            }
            cx = a[4], cy = a[5];
            break;
        }
        case 'Z':
            if (!open) goto bad;
            st = dr_point(b, sx, sy, source, err);
            cx = sx, cy = sy, open = false, cmd = 0;
            break;
        default:
            return cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": path command '%c' is not supported (M, L, H, V, C, Z)",
                                source, line, cmd);
        }
    }
    return st;
bad:
    return cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": path command '%c': missing or bad numbers", source, line, cmd);
}

cs_status cs_drawing_parse_svg(const char *text, const char *source, cs_drawing *out, cs_error *err)
{
    memset(out, 0, sizeof *out);
    dr_build b = {out, 0, 0, NULL, 0};
    cs_status st = CS_OK;
    int64_t line = 1;
    const char *counted = text;
    for (const char *p = strchr(text, '<'); p && st == CS_OK; p = strchr(p + 1, '<')) {
        for (; counted < p; ++counted) line += *counted == '\n';
        if (!strncmp(p, "<!--", 4)) {
            const char *e = strstr(p, "-->");
            if (!e) break;
            p = e;
            continue;
        }
        bool path = !strncmp(p, "<path", 5) && (isspace((unsigned char)p[5]) || p[5] == '/');
        bool poly = (!strncmp(p, "<polyline", 9) && isspace((unsigned char)p[9])) ||
                    (!strncmp(p, "<polygon", 8) && isspace((unsigned char)p[8]));
        if (!path && !poly) continue;
        const char *end = strchr(p, '>');
        if (!end) {
            st = cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": unterminated tag", source, line);
            break;
        }
        char *v = svg_attr(p + 1, end, path ? "d" : "points");
        if (!v) continue;
        if (path) {
            st = svg_path(&b, v, line, source, err);
        } else {
            const char *q = v;
            double x, y;
            st = dr_begin(&b, p[5] == 'g' ? "polygon" : "polyline", line, err);
            while (st == CS_OK && svg_number(&q, &x)) {
                if (!svg_number(&q, &y)) {
                    st = cs_error_set(err, CS_ERR_PARSE, "%s: line %" PRId64 ": points: an odd number of coordinates",
                                      source, line);
                    break;
                }
                st = dr_point(&b, x, y, source, err);
            }
            if (st == CS_OK && p[5] == 'g' && b.cur->npoints > 0) st = dr_point(&b, b.cur->xy[0], b.cur->xy[1], source, err);
        }
        cs_free(v);
    }
    if (st == CS_OK) st = dr_finish(out, 1e-3, -1, source, err);
    if (st != CS_OK) cs_drawing_free(out);
    return st;
}

cs_status cs_drawing_load(const char *path, cs_drawing *out, cs_error *err)
{
    memset(out, 0, sizeof *out);
    size_t n = strlen(path);
    bool dxf = n > 4 && !strcasecmp(path + n - 4, ".dxf"), svg = n > 4 && !strcasecmp(path + n - 4, ".svg");
    if (!dxf && !svg) return cs_error_set(err, CS_ERR_INVALID, "%s: a drawing is a .dxf or .svg file", path);
    char *text = cs_read_file(path, NULL, err);
    if (!text) return err->status;
    cs_status st = dxf ? cs_drawing_parse_dxf(text, path, out, err) : cs_drawing_parse_svg(text, path, out, err);
    cs_free(text);
    return st;
}
