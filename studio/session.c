/* The studio's model (docs/studio.md): one base design (or linkage) as loaded, generated or
 * uploaded, the current design (the base with the page's edits applied to it, so that a slider
 * re-edits the base instead of piling edits up), its flat linkage and the deployed states solved so
 * far, each kept as a snapshot of the linkage (state, joint and reference frames: cshell/linkage.h)
 * so that a deployment can start from the solved angle nearest its target (thesis §4.7: the
 * interactive tool re-solves from the last equilibrium). Every call answers with JSON text; nothing
 * here knows HTTP. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "session_impl.h"

/* ---------------------------------------------------------------------------------- */
/* Replies */

void cs_studio_reply_free(cs_studio_reply *r)
{
    cs_free(r->body);
    memset(r, 0, sizeof *r);
}

/* A reply holding text (taken). */
static void reply_take(cs_studio_reply *r, int http, char *text, const char *type)
{
    r->http = http, r->body = text, r->size = text ? strlen(text) : 0, r->type = type;
}

void cs_studio_reply_error(cs_studio_reply *r, int http, const char *status, int64_t id, const char *fmt, ...)
{
    char msg[CS_ERROR_MSG_LEN + 64];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    json_t *o = json_object();
    json_object_set_new(o, "error", json_string(msg));
    json_object_set_new(o, "status", json_string(status));
    if (id >= 0) json_object_set_new(o, "id", json_integer(id));
    char *text = json_dumps(o, JSON_COMPACT);
    json_decref(o);
    if (!text) text = cs_strdup("{\"error\":\"out of memory\",\"status\":\"nomem\"}");
    cs_studio_reply_free(r);
    reply_take(r, http, text, "application/json");
}

/* The HTTP status of a library status: bad input 400, numerical failures 422, the rest 500. */
static int http_of(cs_status st)
{
    switch (st) {
    case CS_ERR_INVALID:
    case CS_ERR_PARSE: return 400;
    case CS_ERR_NOMEM:
    case CS_ERR_IO: return 500;
    default: return 422;
    }
}

void csi_studio_reply_status(cs_studio_reply *r, const cs_error *err, int64_t id)
{
    cs_studio_reply_error(r, http_of(err->status), cs_status_name(err->status), id, "%s", err->message);
}

/* JSON number, null when not finite (JSON has no NaN). */
json_t *csi_studio_num(double v) { return isfinite(v) ? json_real(v) : json_null(); }

/* Significant digits of the geometry members (joints, rods): drawn in single precision by
 * the page (about 7 digits), 1e-10 m on a 1 m shell; the scalar results keep 17 (they round-trip and
 * are compared with the tool's). About half the bytes of 17 digits and of the time to print them. */
#define STUDIO_DISPLAY_DIGITS 9

/* A growing text (failed: out of memory, the text dropped). */
typedef struct text_buf {
    char *p;
    size_t n, cap;
    bool failed;
} text_buf;

static void put(text_buf *b, const char *s, size_t n)
{
    if (b->failed) return;
    if (b->n + n + 1 > b->cap) {
        size_t cap = b->cap ? 2 * b->cap : 4096;
        while (cap < b->n + n + 1) cap *= 2;
        char *p = cs_realloc(b->p, cap);
        if (!p) {
            b->failed = true;
            return;
        }
        b->p = p, b->cap = cap;
    }
    memcpy(b->p + b->n, s, n);
    b->n += n;
    b->p[b->n] = '\0';
}

/* round(v 10^k), v > 0, for the k of a 9-digit mantissa (subnormal v too): one exact power of ten
 * (to 1e22) and one rounding for the usual magnitudes, pow beyond. */
static double scaled(double v, int k)
{
    static const double p10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                 1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    if (k > 300) v *= 1e300, k -= 300;
    int a = k < 0 ? -k : k;
    double p = a <= 22 ? p10[a] : pow(10, a);
    return nearbyint(k >= 0 ? v * p : v / p);
}

/* v with STUDIO_DISPLAY_DIGITS significant digits as a JSON number (null when not finite): the
 * digits of round(|v| 10^(8 − e)), e its decimal exponent, trailing zeros dropped, positional from
 * 1e-4 to 1e9 and with an exponent outside, as %.9g. The product with an exact power of ten is
 * rounded once, so a digit may differ from printf's exact expansion only where that rounding
 * crosses a half (the value stays within 5e-10 relative). The replies' geometry is mostly these
 * numbers: printing them with printf was the largest part of a reply after the solve. */
static void put_display(text_buf *b, double v)
{
    char s[40];
    size_t n = 0;
    if (!isfinite(v)) {
        put(b, "null", 4);
        return;
    }
    if (v == 0) {
        put(b, "0", 1);
        return;
    }
    if (v < 0) s[n++] = '-', v = -v;
    int e2;
    frexp(v, &e2);
    int e = (int)floor((e2 - 1) * 0.30102999566398120); /* from log10(2): e or one less */
    double m = scaled(v, 8 - e);
    if (m >= 1e9) m = scaled(v, 7 - e), ++e; /* the estimate or the rounding reached the next decade */
    if (m < 1e8) m = scaled(v, 9 - e), --e; /* (a floating-point slip of the estimate) */
    if (m >= 1e9) m = 1e8, ++e;               /* ... that rounds up to the power of ten itself */
    char d[10];
    long long mi = (long long)m;
    for (int k = 8; k >= 0; --k) d[k] = (char)('0' + mi % 10), mi /= 10;
    int nd = 9;
    while (nd > 1 && d[nd - 1] == '0') --nd;
    if (e >= -4 && e < 9) {
        if (e < 0) {
            s[n++] = '0', s[n++] = '.';
            for (int k = -1; k > e; --k) s[n++] = '0';
            for (int k = 0; k < nd; ++k) s[n++] = d[k];
        } else {
            for (int k = 0; k <= e; ++k) s[n++] = k < nd ? d[k] : '0';
            if (nd > e + 1) {
                s[n++] = '.';
                for (int k = e + 1; k < nd; ++k) s[n++] = d[k];
            }
        }
    } else {
        s[n++] = d[0];
        if (nd > 1) {
            s[n++] = '.';
            for (int k = 1; k < nd; ++k) s[n++] = d[k];
        }
        n += (size_t)snprintf(s + n, sizeof s - n, "e%d", e);
    }
    put(b, s, n);
}

/* An object key and its colon: plain ASCII as it is, anything else escaped by jansson. */
static void put_key(text_buf *b, const char *key)
{
    size_t n = 0;
    while (key[n] >= 0x20 && key[n] < 0x7f && key[n] != '"' && key[n] != '\\') ++n;
    if (key[n] == '\0') {
        put(b, "\"", 1), put(b, key, n), put(b, "\":", 2);
        return;
    }
    json_t *k = json_string(key);
    char *text = k ? json_dumps(k, JSON_ENCODE_ANY) : NULL;
    if (text) put(b, text, strlen(text)), put(b, ":", 1);
    else b->failed = true;
    cs_free(text);
    json_decref(k);
}

/* v's JSON text with its reals as put_display writes them (the strings and integers as jansson). */
static void put_value(text_buf *b, const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_REAL: put_display(b, json_real_value(v)); break;
    case JSON_ARRAY:
        put(b, "[", 1);
        for (size_t i = 0; i < json_array_size(v); ++i) {
            if (i) put(b, ",", 1);
            put_value(b, json_array_get(v, i));
        }
        put(b, "]", 1);
        break;
    case JSON_OBJECT: {
        const char *key;
        json_t *m;
        bool first = true;
        put(b, "{", 1);
        json_object_foreach((json_t *)v, key, m) {
            if (!first) put(b, ",", 1);
            first = false;
            put_key(b, key);
            put_value(b, m);
        }
        put(b, "}", 1);
        break;
    }
    default: {
        char *text = json_dumps(v, JSON_ENCODE_ANY | JSON_COMPACT);
        if (text) put(b, text, strlen(text));
        else b->failed = true;
        cs_free(text);
    }
    }
}

/* root's text (NULL when out of memory): the geometry members ("joints", "rods") at
 * STUDIO_DISPLAY_DIGITS (put_display), the rest round-trip (17 digits). */
static char *dump(json_t *root)
{
    static const char *const display[] = {"joints", "rods"};
    json_t *rest = json_copy(root);
    for (size_t k = 0; rest && k < sizeof display / sizeof *display; ++k) json_object_del(rest, display[k]);
    char *a = rest ? json_dumps(rest, JSON_COMPACT | JSON_REAL_PRECISION(17)) : NULL;
    json_decref(rest);
    if (!a) return NULL;
    text_buf b = {0};
    size_t na = strlen(a);
    put(&b, a, na - 1); /* without its closing brace */
    bool first = na == 2; /* rest is {} */
    for (size_t k = 0; k < sizeof display / sizeof *display; ++k) {
        json_t *g = json_object_get(root, display[k]);
        if (!g) continue;
        if (!first) put(&b, ",", 1);
        first = false;
        put_key(&b, display[k]);
        put_value(&b, g);
    }
    put(&b, "}", 1);
    cs_free(a);
    if (b.failed) cs_free(b.p), b.p = NULL;
    return b.p;
}

/* root as the reply (consumed). */
void csi_studio_reply_json(cs_studio_reply *r, json_t *root)
{
    char *text = root ? dump(root) : NULL;
    json_decref(root);
    if (!text) {
        cs_studio_reply_error(r, 500, "nomem", -1, "out of memory");
        return;
    }
    cs_studio_reply_free(r);
    reply_take(r, 200, text, "application/json");
}

int64_t cs_studio_request_id(const char *body)
{
    json_t *root = body ? json_loads(body, 0, NULL) : NULL;
    json_t *id = json_object_get(root, "id");
    int64_t v = json_is_integer(id) && json_integer_value(id) >= 0 ? (int64_t)json_integer_value(id) : -1;
    json_decref(root);
    return v;
}

/* The request body as a JSON object; NULL after an error reply. */
json_t *csi_studio_request_object(const char *body, int64_t id, cs_studio_reply *r)
{
    json_error_t je;
    json_t *root = json_loads(body ? body : "", 0, &je);
    if (!root) {
        cs_studio_reply_error(r, 400, "parse", id, "request body: line %d, column %d: %s", je.line, je.column, je.text);
        return NULL;
    }
    if (!json_is_object(root)) {
        json_decref(root);
        cs_studio_reply_error(r, 400, "invalid", id, "request body: expected a JSON object");
        return NULL;
    }
    return root;
}

/* ---------------------------------------------------------------------------------- */
/* Session */

cs_studio_session *cs_studio_session_create(const char *tmpdir)
{
    /* jansson's blocks through the library's allocator, as the library's readers set it
     * (docs/architecture.md "Allocation"): a value made here may be freed after a reader ran */
    json_set_alloc_funcs(cs_malloc, cs_free);
    cs_studio_session *s = cs_calloc(1, sizeof *s);
    if (!s) return NULL;
    s->tmpdir = cs_strdup(tmpdir);
    if (!s->tmpdir) cs_free(s), s = NULL;
    return s;
}

static void clear_cache(cs_studio_session *s)
{
    for (int k = 0; k < s->ncache; ++k) cs_linkage_snapshot_destroy(&s->cache[k].snap);
    cs_linkage_snapshot_destroy(&s->warm);
    cs_free(s->warm_params), s->warm_params = NULL;
    s->ncache = 0, s->last = -1;
}

/* Drop the current design (not the base). */
static void clear_current(cs_studio_session *s)
{
    clear_cache(s);
    cs_linkage_destroy(&s->lk);
    cs_linkage_file_destroy(&s->file);
    cs_design_file_destroy(&s->design);
    cs_free(s->text), s->text = NULL;
    cs_free(s->pending), s->pending = NULL;
    cs_free(s->flat), s->flat = NULL;
    cs_free(s->vm), cs_free(s->vm_key), cs_free(s->vm_scratch);
    s->vm = s->vm_key = s->vm_scratch = NULL;
    s->deployed = false;
}

const double *csi_studio_state_stress(cs_studio_session *s, double *vmax, cs_error *err)
{
    cs_linkage *lk = s->lk;
    int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk), nv = cs_linkage_von_mises_count(lk);
    const double *q = cs_linkage_state(lk);
    bool fresh = !s->vm_key;
    if (fresh) { /* sized for this linkage: freed with it (clear_current) */
        s->vm = cs_malloc(sizeof(double) * (size_t)(nv + 1));
        s->vm_key = cs_malloc(sizeof(double) * (size_t)(n + np + 1));
        s->vm_scratch = cs_malloc(sizeof(double) * (size_t)(np + 1));
        if (!s->vm || !s->vm_key || !s->vm_scratch) {
            cs_free(s->vm), cs_free(s->vm_key), cs_free(s->vm_scratch);
            s->vm = s->vm_key = s->vm_scratch = NULL;
            cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
            return NULL;
        }
    }
    cs_linkage_params_get(lk, s->vm_scratch);
    if (!fresh && memcmp(s->vm_key, q, sizeof(double) * (size_t)n) == 0 &&
        memcmp(s->vm_key + n, s->vm_scratch, sizeof(double) * (size_t)np) == 0) {
        *vmax = s->vm_max;
        return s->vm;
    }
    memset(s->vm_key, 0xff, sizeof(double) * (size_t)n); /* no key (NaN) until computed */
    if (cs_linkage_von_mises(lk, q, cs_linkage_file_stress(s->file), s->vm, &s->vm_max, err) != CS_OK) return NULL;
    memcpy(s->vm_key, q, sizeof(double) * (size_t)n);
    memcpy(s->vm_key + n, s->vm_scratch, sizeof(double) * (size_t)np);
    *vmax = s->vm_max;
    return s->vm;
}

void cs_studio_session_destroy(cs_studio_session **ps)
{
    cs_studio_session *s = *ps;
    if (!s) return;
    clear_current(s);
    cs_design_file_destroy(&s->base);
    cs_free(s->base_text), cs_free(s->edits), cs_free(s->tmpdir);
    cs_free(s);
    *ps = NULL;
}

/* The value of the "format" member of a file's text, or "" (the readers then word the error). */
static void text_format(const char *text, char *out, size_t n)
{
    json_t *root = json_loads(text, 0, NULL);
    const char *f = json_string_value(json_object_get(root, "format"));
    snprintf(out, n, "%s", f ? f : "");
    json_decref(root);
}

/* Joint positions (3 per joint) and rods (points, material frames per edge, optional per-vertex
 * stress) of the linkage's accepted state. */
json_t *csi_studio_state_geometry(cs_linkage *lk, const double *vm)
{
    json_t *o = json_object(), *rods = json_array(), *joints = json_array();
    const double *q = cs_linkage_state(lk);
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        int64_t v = cs_linkage_joint_var(lk, j) + CS_LINKAGE_P;
        for (int c = 0; c < 3; ++c) json_array_append_new(joints, json_real(q[v + c]));
    }
    for (int64_t seg = 0; seg < cs_linkage_nsegments(lk); ++seg) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, seg);
        const double *x = cs_linkage_segment_state(lk, seg);
        int64_t nv = cs_rod_nvertices(rod);
        json_t *rj = json_object(), *pts = json_array(), *d1 = json_array(), *d2 = json_array();
        for (int64_t i = 0; i < 3 * nv; ++i) json_array_append_new(pts, csi_studio_num(x[i]));
        for (int64_t e = 0; e + 1 < nv; ++e) {
            double t[3], a[3], b[3];
            cs_rod_material_frame(rod, x, e, t, a, b);
            for (int c = 0; c < 3; ++c) json_array_append_new(d1, csi_studio_num(a[c])), json_array_append_new(d2, csi_studio_num(b[c]));
        }
        json_object_set_new(rj, "points", pts);
        json_object_set_new(rj, "d1", d1);
        json_object_set_new(rj, "d2", d2);
        json_array_append_new(rods, rj);
    }
    if (vm) csi_studio_rod_field(rods, lk, "stress", vm);
    json_object_set_new(o, "joints", joints);
    json_object_set_new(o, "rods", rods);
    return o;
}

void csi_studio_rod_field(json_t *rods, const cs_linkage *lk, const char *name, const double *values)
{
    int64_t ov = 0;
    for (int64_t seg = 0; seg < cs_linkage_nsegments(lk); ++seg) {
        int64_t nv = cs_rod_nvertices(cs_linkage_segment_rod(lk, seg));
        json_t *a = json_array();
        for (int64_t i = 0; i < nv; ++i) json_array_append_new(a, csi_studio_num(values[ov + i]));
        json_object_set_new(json_array_get(rods, (size_t)seg), name, a);
        ov += nv;
    }
}

/* The section's outline (u along d1, v along d2), for the page's tubes. */
static json_t *section_json(const cs_linkage_file *f)
{
    json_t *a = json_array();
    const cs_section *sec = cs_linkage_file_section(f);
    const double *uv = NULL;
    int m = sec ? cs_section_outline(sec, &uv) : 0;
    for (int k = 0; k < m; ++k) {
        json_t *p = json_array();
        json_array_append_new(p, csi_studio_num(uv[2 * k])), json_array_append_new(p, csi_studio_num(uv[2 * k + 1]));
        json_array_append_new(a, p);
    }
    return a;
}

/* The flat (start) state of the new linkage as GET /api/flat's JSON. */
static cs_status flat_text(cs_studio_session *s, cs_error *err)
{
    json_t *o = csi_studio_state_geometry(s->lk, NULL);
    json_object_set_new(o, "revision", json_integer(s->revision));
    json_object_set_new(o, "angle_deg", csi_studio_num(s->cache[0].alpha / CS_DEG));
    s->flat = dump(o);
    json_decref(o);
    return s->flat ? CS_OK : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
}

/* Record the linkage's accepted state at ᾱ as solved (replacing one at the same angle; when full,
 * the oldest after the start state). */
static cs_status remember(cs_studio_session *s, const cs_deploy_step *rec, cs_error *err)
{
    int k = -1;
    for (int i = 1; i < s->ncache && k < 0; ++i)
        if (fabs(s->cache[i].alpha - rec->alpha_bar) < 1e-12) k = i;
    if (k < 0 && s->ncache < STUDIO_MAX_SOLVED) k = s->ncache++;
    if (k < 0) {
        cs_linkage_snapshot *old = s->cache[1].snap;
        memmove(s->cache + 1, s->cache + 2, sizeof(solved) * (STUDIO_MAX_SOLVED - 2));
        k = STUDIO_MAX_SOLVED - 1;
        s->cache[k].snap = old;
    }
    if (!s->cache[k].snap && !(s->cache[k].snap = cs_linkage_snapshot_create(s->lk, err))) {
        if (k == s->ncache - 1) --s->ncache;
        return err->status;
    }
    cs_linkage_snapshot_save(s->cache[k].snap, s->lk);
    s->cache[k].alpha = rec->alpha_bar, s->cache[k].energy = rec->energy, s->cache[k].torque = rec->torque;
    s->cache[k].max_vm = rec->max_von_mises, s->cache[k].stable = rec->stable;
    if (k > 0) s->last = k;
    return CS_OK;
}

/* The start record of the linkage's accepted state. */
static cs_status start_record(cs_studio_session *s, cs_deploy_step *r, cs_error *err)
{
    const double *q = cs_linkage_state(s->lk);
    memset(r, 0, sizeof *r);
    r->alpha_bar = q[cs_linkage_average_angle_index(s->lk)];
    r->energy = cs_linkage_energy(s->lk, q, &r->terms);
    r->stable = true;
    cs_status st = cs_linkage_torque(s->lk, q, &r->torque, err);
    if (st == CS_OK && !csi_studio_state_stress(s, &r->max_von_mises, err)) st = err->status;
    return st;
}

/* Make lk (taken) the current linkage: of design d, linkage file f and text (each taken), or with f
 * NULL of the variables q (taken) of a pending edit of the base, the current file kept; the base
 * too when as_base (d, f and text given). */
static cs_status adopt(cs_studio_session *s, char *text, cs_design_file *d, cs_linkage_file *f, cs_linkage *lk,
                       double *q, const char *source, bool as_base, cs_error *err)
{
    /* the previous design's last deployed state, when the new linkage has the same variables
     * (a planar edit: the same joints and segments) */
    cs_linkage_snapshot *warm = NULL;
    double warm_alpha = NAN, *warm_params = NULL;
    if (!as_base && s->lk && s->last > 0 && cs_linkage_nvars(s->lk) == cs_linkage_nvars(lk) &&
        cs_linkage_nsegments(s->lk) == cs_linkage_nsegments(lk) && cs_linkage_nparams(s->lk) == cs_linkage_nparams(lk)) {
        int64_t n = 0;
        const double *data = cs_linkage_snapshot_data(s->cache[s->last].snap, &n);
        cs_error werr;
        warm = cs_linkage_snapshot_create(lk, &werr);
        warm_params = cs_malloc(sizeof(double) * (size_t)(cs_linkage_nparams(lk) + 1));
        if (warm && warm_params && cs_linkage_snapshot_set_data(warm, data, n, &werr) == CS_OK) {
            cs_linkage_params_get(s->lk, warm_params);
        } else {
            cs_linkage_snapshot_destroy(&warm);
            cs_free(warm_params), warm_params = NULL;
        }
        warm_alpha = s->cache[s->last].alpha;
    }
    cs_linkage_file *kept = f ? NULL : s->file;
    if (kept) s->file = NULL;
    clear_current(s);
    s->warm = warm, s->warm_alpha = warm_alpha, s->warm_params = warm_params;
    if (as_base) {
        cs_design_file_destroy(&s->base);
        cs_free(s->base_text), s->base_text = NULL;
        cs_free(s->edits), s->edits = cs_strdup("[]");
        s->base_text = cs_strdup(text);
        s->base = d ? cs_design_file_parse(text, source, err) : NULL;
        if (!s->base_text || !s->edits || (d && !s->base)) {
            cs_linkage_destroy(&lk), cs_linkage_file_destroy(&f), cs_design_file_destroy(&d), cs_free(text);
            return cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
        }
        /* edits keeping the base's topology build their linkage from this file's definition, unless
         * an attraction of the file (not in the definition) would be lost */
        json_t *root = d ? json_loads(text, 0, NULL) : NULL;
        s->fast_edit = !root || json_object_get(root, "attraction") ? 0 : json_object_get(root, "pin_node") ? 2 : 1;
        json_decref(root);
    }
    s->text = text, s->design = d, s->file = f ? f : kept, s->lk = lk, s->pending = q;
    ++s->revision;
    cs_deploy_step rec;
    cs_status st = start_record(s, &rec, err);
    if (st == CS_OK) st = remember(s, &rec, err);
    if (st == CS_OK) st = flat_text(s, err);
    cs_linkage_deployment dep = cs_linkage_file_deployment(s->file);
    double target = isnan(dep.angle) ? rec.alpha_bar + dep.delta : dep.angle;
    s->step = isfinite(target) && dep.steps > 0 ? fabs(target - rec.alpha_bar) / dep.steps : CS_DEG;
    s->step = fmin(fmax(s->step, STUDIO_STEP_MIN), STUDIO_STEP_MAX);
    return st;
}

/* The linkage of text's design or linkage, or NULL (err set). */
static cs_linkage *linkage_of(const char *text, const char *source, cs_design_file **d, cs_linkage_file **f,
                              cs_error *err)
{
    char format[64];
    text_format(text, format, sizeof format);
    if (strcmp(format, CS_DESIGN_FORMAT) == 0) {
        *d = cs_design_file_parse(text, source, err);
        *f = *d ? cs_design_file_linkage(*d, err) : NULL;
    } else {
        *f = cs_linkage_file_parse(text, source, err);
    }
    cs_linkage *lk = *f ? cs_linkage_file_create(*f, err) : NULL;
    if (lk && cs_linkage_average_angle_index(lk) < 0) {
        cs_error_set(err, CS_ERR_INVALID, "%s: the linkage has no average opening angle to deploy", source);
        cs_linkage_destroy(&lk);
    }
    if (!lk) cs_linkage_file_destroy(f), cs_design_file_destroy(d);
    return lk;
}

cs_status csi_studio_set_current(cs_studio_session *s, char *text, const char *source, bool as_base, cs_error *err)
{
    cs_design_file *d = NULL;
    cs_linkage_file *f = NULL;
    cs_linkage *lk = linkage_of(text, source, &d, &f, err);
    if (!lk) {
        cs_free(text);
        return err->status;
    }
    s->file_is_base = true; /* a retopologizing edit says otherwise after */
    return adopt(s, text, d, f, lk, NULL, source, as_base, err);
}

const cs_design_file *csi_studio_design(cs_studio_session *s, cs_error *err)
{
    if (s->design || !s->pending) return s->design;
    char *text = cs_design_file_format_q(s->base, s->pending, err);
    cs_design_file *d = text ? cs_design_file_parse(text, "edited design", err) : NULL;
    if (!d) {
        cs_free(text);
        return NULL;
    }
    s->design = d, s->text = text;
    cs_free(s->pending), s->pending = NULL;
    return d;
}

/* The flat linkage of the base design at q (a same-topology edit), built directly: the current
 * file's definition (materials, sections, stacking, actuation: those of every design of the base's
 * topology) with the joints and rest polylines of q as cs_design_file_linkage samples them
 * (cs_design_to_linkage_def), and the pin the linkage reader would choose (the joint nearest the
 * joints' centroid, docs/formats.md "pin_joint", unless the base names it). The same linkage as
 * reading the edited design's file, without formatting, reading and checking it twice (the bulk
 * of an edit's time: docs/studio.md "Speed"). NULL (err set) when the definitions disagree. */
static cs_linkage *linkage_at(const cs_studio_session *s, const double *q, cs_error *err)
{
    const cs_linkage_def *fd = cs_linkage_file_def(s->file);
    cs_rod_edge_props props = cs_design_file_props(s->base);
    cs_design_linkage dl;
    if (cs_design_to_linkage_def(cs_design_file_design(s->base), q, &props, &dl, err) != CS_OK) return NULL;
    int64_t ns = fd->nsegments, nj = fd->njoints;
    cs_linkage_segment_def *segs = dl.def.nsegments == ns && dl.def.njoints == nj ? cs_malloc(sizeof *segs * (size_t)ns) : NULL;
    bool same = segs != NULL;
    for (int64_t k = 0; same && k < ns; ++k) {
        const cs_linkage_segment_def *a = &fd->segments[k], *b = &dl.segments[k];
        same = a->joint_start == b->joint_start && a->joint_end == b->joint_end;
        segs[k] = *a;
        segs[k].npoints = b->npoints, segs[k].points = b->points;
        memcpy(segs[k].free_start, b->free_start, sizeof b->free_start);
        memcpy(segs[k].free_end, b->free_end, sizeof b->free_end);
    }
    cs_linkage *lk = NULL;
    if (same) {
        cs_linkage_def def = *fd;
        def.joint_positions = dl.joint_positions, def.segments = segs;
        if (s->fast_edit == 1) {
            double c[3] = {0, 0, 0}, best = INFINITY;
            for (int64_t j = 0; j < nj; ++j)
                for (int k = 0; k < 3; ++k) c[k] += dl.joint_positions[3 * j + k] / (double)nj;
            for (int64_t j = 0; j < nj; ++j) {
                const double *p = dl.joint_positions + 3 * j;
                double d = sqrt((p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]));
                if (d < best) best = d, def.pin_joint = j;
            }
        }
        lk = cs_linkage_create(&def, err);
    } else {
        cs_error_set(err, CS_ERR_INVALID, "studio: the edited design's linkage does not match the base's");
    }
    cs_free(segs);
    cs_design_linkage_free(&dl);
    return lk;
}

/* Summary of the current design for replies. */
json_t *csi_studio_design_summary(const cs_studio_session *s)
{
    json_t *o = json_object();
    json_object_set_new(o, "revision", json_integer(s->revision));
    json_object_set_new(o, "kind", json_string(s->base ? "design" : "linkage"));
    json_object_set_new(o, "joints", json_integer(cs_linkage_njoints(s->lk)));
    json_object_set_new(o, "segments", json_integer(cs_linkage_nsegments(s->lk)));
    json_object_set_new(o, "angle_deg", csi_studio_num(s->cache[0].alpha / CS_DEG));
    json_object_set_new(o, "step_deg", csi_studio_num(s->step / CS_DEG));
    json_object_set_new(o, "yield_stress", csi_studio_num(s->base ? cs_design_file_yield_stress(s->base) : NAN));
    cs_linkage_deployment dep = cs_linkage_file_deployment(s->file);
    json_object_set_new(o, "deploy_angle_deg", csi_studio_num(dep.angle / CS_DEG));
    json_object_set_new(o, "section", section_json(s->file));
    json_t *edits = json_loads(s->edits ? s->edits : "[]", 0, NULL);
    json_object_set_new(o, "edits", edits ? edits : json_array());
    return o;
}

void cs_studio_load(cs_studio_session *s, const char *text, const char *source, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    char *copy = cs_strdup(text);
    if (!copy) {
        cs_studio_reply_error(r, 500, "nomem", -1, "out of memory");
        return;
    }
    if (csi_studio_set_current(s, copy, source, true, &err) != CS_OK) {
        csi_studio_reply_status(r, &err, -1);
        return;
    }
    csi_studio_reply_json(r, csi_studio_design_summary(s));
}

void cs_studio_summary(cs_studio_session *s, cs_studio_reply *r)
{
    if (!s->lk) {
        cs_studio_reply_error(r, 404, "invalid", -1, "no design loaded");
        return;
    }
    csi_studio_reply_json(r, csi_studio_design_summary(s));
}

void cs_studio_get_design(cs_studio_session *s, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    if (s->pending && !csi_studio_design(s, &err)) {
        csi_studio_reply_status(r, &err, -1);
        return;
    }
    if (!s->text) {
        cs_studio_reply_error(r, 404, "invalid", -1, "no design loaded");
        return;
    }
    char *copy = cs_strdup(s->text);
    if (!copy) {
        cs_studio_reply_error(r, 500, "nomem", -1, "out of memory");
        return;
    }
    cs_studio_reply_free(r);
    reply_take(r, 200, copy, "application/json");
}

/* ---------------------------------------------------------------------------------- */
/* Generate and edit */

/* The reply of a call that made a new current design: its summary, or the error of err. */
static void reply_design(cs_studio_session *s, cs_status st, const cs_error *err, int64_t id, cs_studio_reply *r)
{
    if (st != CS_OK) {
        csi_studio_reply_status(r, err, id);
        return;
    }
    json_t *o = csi_studio_design_summary(s);
    json_object_set_new(o, "id", json_integer(id));
    csi_studio_reply_json(r, o);
}

/* An option's value as text: a string as is, a number shortest, true as a flag (NULL); false
 * when it is none of these (or false: a flag left off). */
static bool option_text(json_t *v, char *buf, size_t n, const char **out)
{
    if (json_is_string(v)) *out = json_string_value(v);
    else if (json_is_integer(v)) snprintf(buf, n, "%lld", (long long)json_integer_value(v)), *out = buf;
    else if (json_is_real(v)) snprintf(buf, n, "%.17g", json_real_value(v)), *out = buf;
    else if (json_is_true(v)) *out = NULL;
    else return false;
    return true;
}

/* The family options of body.options into def. */
static cs_status family_options(json_t *opts, cs_family_def *def, cs_error *err)
{
    const char *key;
    json_t *v;
    json_object_foreach(opts, key, v) {
        json_t *one = json_is_array(v) ? NULL : v; /* a repeated option (polar-edit): an array */
        size_t n = json_is_array(v) ? json_array_size(v) : 1;
        for (size_t i = 0; i < n; ++i) {
            json_t *item = one ? one : json_array_get(v, i);
            char buf[64];
            const char *text = NULL;
            if (!cs_family_option_kinds(key))
                return cs_error_set(err, CS_ERR_INVALID, "options.%s: not a family option", key);
            if (json_is_false(item)) continue;
            if (!option_text(item, buf, sizeof buf, &text) || (!text && !cs_family_option_is_flag(key)))
                return cs_error_set(err, CS_ERR_INVALID, "options.%s: expected a number or a string", key);
            cs_status st = cs_family_def_set(def, key, text, err);
            if (st != CS_OK) return st;
        }
    }
    return cs_family_def_check(def, err);
}

/* Apply the edits (an array of edit strings, cshell/design_edit.h) to L in order. */
static cs_status apply_edits(cs_layout *L, json_t *edits, cs_error *err)
{
    if (edits && !json_is_array(edits)) return cs_error_set(err, CS_ERR_INVALID, "edits: expected an array of strings");
    if (json_array_size(edits) > STUDIO_MAX_EDITS)
        return cs_error_set(err, CS_ERR_INVALID, "edits: at most %d edits", STUDIO_MAX_EDITS);
    for (size_t i = 0; i < json_array_size(edits); ++i) {
        const char *spec = json_string_value(json_array_get(edits, i));
        if (!spec) return cs_error_set(err, CS_ERR_INVALID, "edits[%zu]: expected a string", i);
        cs_edit e;
        cs_status st = cs_edit_parse(spec, &e, err);
        if (st == CS_OK) st = cs_edit_apply(L, &e, err);
        if (st == CS_OK) {
            cs_edit_free(&e);
            continue;
        }
        if (st != CS_ERR_NOMEM) {
            cs_error inner = *err;
            cs_error_set(err, st == CS_ERR_NUMERIC ? CS_ERR_INVALID : st, "edits[%zu] '%s': %s", i, spec, inner.message);
        }
        cs_edit_free(&e);
        return err->status;
    }
    return CS_OK;
}

/* A number member of o, or def when absent; false when present but not a number. */
static bool member_number(json_t *o, const char *key, double def, double *out)
{
    json_t *v = json_object_get(o, key);
    *out = v ? json_number_value(v) : def;
    return !v || json_is_number(v);
}

void cs_studio_generate(cs_studio_session *s, const char *body, int64_t id, cs_studio_reply *r)
{
    json_t *root = csi_studio_request_object(body, id, r);
    if (!root) return;
    cs_error err;
    cs_error_clear(&err);
    cs_family_kind kind = CS_FAMILY_LATTICE;
    const char *fam = json_string_value(json_object_get(root, "family"));
    json_t *opts = json_object_get(root, "options"), *mat = json_object_get(root, "design");
    cs_layout L;
    memset(&L, 0, sizeof L);
    cs_family_def def = cs_family_def_default(kind);
    cs_status st = fam ? cs_family_kind_parse(fam, &kind, &err)
                       : cs_error_set(&err, CS_ERR_INVALID, "family: expected \"lattice\", \"rhombic\", \"annulus\" or \"ring\"");
    if (st == CS_OK) cs_family_def_free(&def), def = cs_family_def_default(kind);
    if (st == CS_OK && opts && !json_is_object(opts)) st = cs_error_set(&err, CS_ERR_INVALID, "options: expected an object");
    if (st == CS_OK && mat && !json_is_object(mat)) st = cs_error_set(&err, CS_ERR_INVALID, "design: expected an object");
    if (st == CS_OK) st = family_options(opts, &def, &err);
    if (st == CS_OK) st = cs_family_layout(&def, &L, &err);
    if (st == CS_OK) st = apply_edits(&L, json_object_get(root, "edits"), &err);
    /* the design's material and section, in the units of `cshell generate` (GPa, mm) */
    double young = 0, nu = 0, density = 0, width = 0, thickness = 0, edges = 0, angle = NAN, steps = 0;
    if (st == CS_OK && !(member_number(mat, "young", 26, &young) && member_number(mat, "poisson", 0.28, &nu) &&
                         member_number(mat, "density", 1900, &density) && member_number(mat, "width", 10, &width) &&
                         member_number(mat, "thickness", 1.5, &thickness) &&
                         member_number(mat, "edges_per_segment", 8, &edges) &&
                         member_number(mat, "deploy_angle", NAN, &angle) && member_number(mat, "deploy_steps", 0, &steps)))
        st = cs_error_set(&err, CS_ERR_INVALID, "design: young, poisson, density, width, thickness, "
                                                "edges_per_segment, deploy_angle, deploy_steps must be numbers");
    if (st == CS_OK && !(edges >= 5 && edges <= 10000 && steps >= 0 && steps <= 100000))
        st = cs_error_set(&err, CS_ERR_INVALID, "design: edges_per_segment in [5, 10000], deploy_steps in [0, 100000]");
    char *text = NULL;
    if (st == CS_OK) {
        cs_design_write_def w = cs_design_write_def_default();
        w.name = fam, w.description = "cshell studio";
        w.E = young * 1e9, w.nu = nu, w.density = density, w.width = width * 1e-3, w.height = thickness * 1e-3;
        w.control_points = L.control_points, w.edges_per_segment = (int64_t)edges;
        w.nnodes = L.nnodes, w.xy = L.xy, w.ncurves = L.ncurves, w.curves = L.curves;
        w.offsets = L.control_points > 0 ? L.offsets : NULL;
        w.deploy_angle_deg = angle, w.deploy_steps = (int)steps;
        text = cs_design_file_format_text(&w, &err);
        st = text ? CS_OK : err.status;
    }
    if (st == CS_OK) st = csi_studio_set_current(s, text, "generated design", true, &err);
    cs_layout_free(&L);
    cs_family_def_free(&def);
    json_decref(root);
    reply_design(s, st, &err, id, r);
}

/* Does the edited layout keep the base design's nodes, curves and k (the variables q of the base
 * then describe it: Möbius, RBF and the other planar maps)? */
static bool same_topology(const cs_design_file *f, const cs_layout *L)
{
    const cs_design_def *d = cs_design_file_def(f);
    if (d->nnodes != L->nnodes || d->ncurves != L->ncurves || d->control_points != L->control_points) return false;
    for (int64_t c = 0; c < L->ncurves; ++c) {
        if (d->curves[c].nnodes != L->curve_start[c + 1] - L->curve_start[c]) return false;
        for (int64_t i = 0; i < d->curves[c].nnodes; ++i)
            if (d->curves[c].nodes[i] != L->curve_nodes[L->curve_start[c] + i]) return false;
    }
    return true;
}

/* The base design's text with the edited layout's nodes, curves and offsets; the members that
 * name nodes (actuation, pin, weights, symmetry) are dropped with the old numbering. */
static char *retopologized_text(const char *base_text, const cs_layout *L, cs_error *err)
{
    json_t *root = json_loads(base_text, 0, NULL), *nodes = json_array(), *curves = json_array(), *offs = json_array();
    for (int64_t i = 0; i < L->nnodes; ++i)
        json_array_append_new(nodes, json_pack("[ff]", L->xy[2 * i], L->xy[2 * i + 1]));
    int64_t seg = 0;
    for (int64_t c = 0; c < L->ncurves; ++c) {
        json_t *cv = json_array();
        for (int64_t i = L->curve_start[c]; i < L->curve_start[c + 1]; ++i)
            json_array_append_new(cv, json_integer(L->curve_nodes[i]));
        json_array_append_new(curves, cv);
        for (int64_t i = L->curve_start[c]; i + 1 < L->curve_start[c + 1]; ++i, ++seg) {
            json_t *o = json_array();
            for (int64_t k = 0; k < L->control_points; ++k)
                json_array_append_new(o, json_real(L->offsets[seg * L->control_points + k]));
            json_array_append_new(offs, o);
        }
    }
    json_object_set_new(root, "nodes", nodes);
    json_object_set_new(root, "curves", curves);
    json_object_set_new(root, "control_points", json_integer(L->control_points));
    if (L->control_points > 0) json_object_set_new(root, "offsets", offs);
    else json_object_del(root, "offsets"), json_decref(offs);
    static const char *const dropped[] = {"actuation", "pin_node", "target_weights", "symmetry"};
    for (size_t k = 0; k < sizeof dropped / sizeof *dropped; ++k) json_object_del(root, dropped[k]);
    char *text = json_dumps(root, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(17));
    json_decref(root);
    if (!text) cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    return text;
}

void cs_studio_edit(cs_studio_session *s, const char *body, int64_t id, cs_studio_reply *r)
{
    json_t *root = csi_studio_request_object(body, id, r);
    if (!root) return;
    if (!s->base) {
        json_decref(root);
        cs_studio_reply_error(r, 400, "invalid", id, "edits need a design (cshell.design/1), not a linkage");
        return;
    }
    cs_error err;
    cs_error_clear(&err);
    cs_layout L;
    memset(&L, 0, sizeof L);
    json_t *edits = json_object_get(root, "edits");
    cs_status st = cs_layout_from_design(cs_design_file_design(s->base), cs_design_file_q(s->base),
                                         cs_design_file_families(s->base), &L, &err);
    if (st == CS_OK) st = apply_edits(&L, edits ? edits : NULL, &err);
    char *text = NULL;
    if (st == CS_OK && same_topology(s->base, &L)) {
        int64_t nv = cs_design_nvars(cs_design_file_design(s->base));
        double *q = cs_malloc(sizeof(double) * (size_t)nv);
        if (q) {
            memcpy(q, L.xy, sizeof(double) * 2 * (size_t)L.nnodes);
            if (nv > 2 * L.nnodes) memcpy(q + 2 * L.nnodes, L.offsets, sizeof(double) * (size_t)(nv - 2 * L.nnodes));
        } else {
            st = cs_error_set(&err, CS_ERR_NOMEM, "studio: out of memory");
        }
        cs_linkage *lk = st == CS_OK && s->fast_edit && s->file_is_base && s->lk ? linkage_at(s, q, &err) : NULL;
        if (lk) {
            st = adopt(s, NULL, NULL, NULL, lk, q, "edited design", false, &err);
            q = NULL;
        } else if (st == CS_OK) {
            cs_error_clear(&err);
            text = cs_design_file_format_q(s->base, q, &err);
            st = text ? csi_studio_set_current(s, text, "edited design", false, &err) : err.status;
        }
        cs_free(q);
    } else if (st == CS_OK) {
        text = retopologized_text(s->base_text, &L, &err);
        st = text ? csi_studio_set_current(s, text, "edited design", false, &err) : err.status;
        if (st == CS_OK) s->file_is_base = false;
    }
    if (st == CS_OK) {
        cs_free(s->edits);
        s->edits = edits ? json_dumps(edits, JSON_COMPACT) : cs_strdup("[]");
    }
    cs_layout_free(&L);
    json_decref(root);
    reply_design(s, st, &err, id, r);
}

/* ---------------------------------------------------------------------------------- */
/* Deploy */

typedef struct stop_ctx {
    cs_studio_stop stop;
    void *ctx;
    int64_t seq;
    bool stopped;
} stop_ctx;

static bool on_step(void *ctx, int step, int nsteps, const cs_deploy_step *rec)
{
    (void)step, (void)nsteps, (void)rec;
    stop_ctx *c = ctx;
    if (c->stop && c->stop(c->ctx, c->seq)) c->stopped = true;
    return !c->stopped;
}

/* The solved states as [angle_deg, energy, torque, max von Mises, stable], by angle. */
static json_t *history_json(const cs_studio_session *s)
{
    int order[STUDIO_MAX_SOLVED];
    for (int k = 0; k < s->ncache; ++k) order[k] = k;
    for (int i = 1; i < s->ncache; ++i)
        for (int j = i; j > 0 && s->cache[order[j]].alpha < s->cache[order[j - 1]].alpha; --j) {
            int t = order[j];
            order[j] = order[j - 1], order[j - 1] = t;
        }
    json_t *a = json_array();
    for (int k = 0; k < s->ncache; ++k) {
        const solved *c = &s->cache[order[k]];
        json_array_append_new(a, json_pack("[ooooo]", csi_studio_num(c->alpha / CS_DEG), csi_studio_num(c->energy), csi_studio_num(c->torque),
                                           csi_studio_num(c->max_vm), json_boolean(c->stable)));
    }
    return a;
}

/* Histogram of the joints' opening angles in STUDIO_HIST_BIN_DEG bins over [0, 180). */
static json_t *angles_json(cs_linkage *lk, cs_error *err)
{
    int64_t nj = cs_linkage_njoints(lk);
    double *alpha = cs_malloc(sizeof(double) * (size_t)(nj + 1));
    if (!alpha) {
        cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
        return NULL;
    }
    cs_linkage_opening_angles(lk, cs_linkage_state(lk), alpha);
    enum { NBINS = 180 / STUDIO_HIST_BIN_DEG };
    int64_t counts[NBINS] = {0};
    double lo = INFINITY, hi = -INFINITY, sum = 0;
    for (int64_t j = 0; j < nj; ++j) {
        double a = alpha[j] / CS_DEG;
        int b = (int)floor(a / STUDIO_HIST_BIN_DEG);
        counts[b < 0 ? 0 : b >= NBINS ? NBINS - 1 : b]++;
        lo = fmin(lo, a), hi = fmax(hi, a), sum += a;
    }
    cs_free(alpha);
    json_t *o = json_object(), *c = json_array();
    for (int b = 0; b < NBINS; ++b) json_array_append_new(c, json_integer(counts[b]));
    json_object_set_new(o, "bin_deg", json_integer(STUDIO_HIST_BIN_DEG));
    json_object_set_new(o, "counts", c);
    json_object_set_new(o, "min_deg", csi_studio_num(lo));
    json_object_set_new(o, "max_deg", csi_studio_num(hi));
    json_object_set_new(o, "mean_deg", csi_studio_num(nj > 0 ? sum / (double)nj : NAN));
    return o;
}

/* The reply of a deployment that reached rec (the linkage's accepted state). */
/* work: the Newton iterations and numeric factorizations it took. */
static void deploy_reply(cs_studio_session *s, const cs_deploy_step *rec, double from, int steps, const int64_t work[2],
                         double seconds, int64_t id, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    double vmax = NAN;
    const double *vm = csi_studio_state_stress(s, &vmax, &err);
    json_t *angles = vm ? angles_json(s->lk, &err) : NULL;
    if (!angles) {
        csi_studio_reply_status(r, &err, id);
        return;
    }
    json_t *o = csi_studio_state_geometry(s->lk, vm);
    json_object_set_new(o, "id", json_integer(id));
    json_object_set_new(o, "revision", json_integer(s->revision));
    json_object_set_new(o, "angle_deg", csi_studio_num(rec->alpha_bar / CS_DEG));
    json_object_set_new(o, "from_deg", csi_studio_num(from / CS_DEG));
    json_object_set_new(o, "steps", json_integer(steps));
    json_object_set_new(o, "iterations", json_integer(work[0]));
    json_object_set_new(o, "factorizations", json_integer(work[1]));
    json_object_set_new(o, "seconds", csi_studio_num(seconds));
    json_object_set_new(o, "energy", csi_studio_num(rec->energy));
    json_object_set_new(o, "terms", json_pack("{sososo}", "stretch", csi_studio_num(rec->terms.stretch), "bend",
                                              csi_studio_num(rec->terms.bend), "twist", csi_studio_num(rec->terms.twist)));
    json_object_set_new(o, "torque", csi_studio_num(rec->torque));
    json_object_set_new(o, "max_von_mises", csi_studio_num(vmax));
    json_object_set_new(o, "yield_stress", csi_studio_num(s->base ? cs_design_file_yield_stress(s->base) : NAN));
    json_object_set_new(o, "stable", json_boolean(rec->stable));
    json_object_set_new(o, "opening_angles", angles);
    json_object_set_new(o, "history", history_json(s));
    csi_studio_reply_json(r, o);
}

/* The solved state nearest ᾱ = angle. */
static int nearest(const cs_studio_session *s, double angle)
{
    int from = 0;
    for (int k = 1; k < s->ncache; ++k)
        if (fabs(s->cache[k].alpha - angle) < fabs(s->cache[from].alpha - angle)) from = k;
    return from;
}

/* The first-order change of the equilibrium q for a change dp of the rest parameters, at an
 * equilibrium whose Hessian is factored in nt: H dq = −(∂²E/∂q∂p) dp (implicit function theorem on
 * ∇E(q, p) = 0; docs/equations.md "Design optimization" uses the same sensitivity), q += dq. */
static cs_status follow_params(cs_linkage *lk, cs_newton *nt, double *q, const double *dp, cs_error *err)
{
    int64_t n = cs_linkage_nvars(lk);
    double *b = cs_malloc(sizeof(double) * (size_t)n), *y = cs_malloc(sizeof(double) * (size_t)n);
    cs_status st = b && y ? cs_linkage_mixed_jvp(lk, q, dp, b, err) : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    if (st == CS_OK) st = cs_newton_solve_last(nt, b, y, err);
    for (int64_t i = 0; st == CS_OK && i < n; ++i) q[i] -= y[i];
    cs_free(b), cs_free(y);
    return st;
}

/* The equilibrium of the current (edited) design at the previous design's deployed angle, from that
 * deployed state: the old equilibrium with the old rest parameters, moved to first order to the new
 * ones (follow_params), then Newton with ᾱ held to the tolerance of a deployment's last step
 * (cs_deploy_def final_gtol_*; a stall there is round-off and accepted); recorded as a solved state.
 * work (in/out) counts the iterations and factorizations. */
cs_status csi_studio_settle(cs_studio_session *s, int64_t work[2], cs_error *err)
{
    cs_linkage *lk = s->lk;
    int64_t n = cs_linkage_nvars(lk), np = cs_linkage_nparams(lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n), *pnew = cs_malloc(sizeof(double) * (size_t)(np + 1));
    cs_deploy_def dd = cs_deploy_def_default();
    cs_newton_def nd = dd.newton;
    nd.gtol_rel = dd.final_gtol_rel, nd.gtol_abs = dd.final_gtol_abs;
    nd.negative_curvature = true;
    cs_model model = cs_linkage_model(lk);
    cs_newton *nt = q && pnew ? cs_newton_create(&model, cs_linkage_fixed(lk), &nd, err) : NULL;
    cs_status st = nt ? CS_OK : q && pnew ? err->status : cs_error_set(err, CS_ERR_NOMEM, "studio: out of memory");
    cs_newton_report rep;
    memset(&rep, 0, sizeof rep);
    if (st == CS_OK) {
        cs_linkage_params_get(lk, pnew);
        cs_linkage_snapshot_restore(s->warm, lk);
        st = cs_linkage_params_set(lk, s->warm_params, err);
        memcpy(q, cs_linkage_state(lk), sizeof(double) * (size_t)n);
    }
    if (st == CS_OK) st = cs_newton_factor_at(nt, q, &rep, err);
    work[1] += rep.factorizations;
    bool predict = st == CS_OK && rep.stable;
    for (int64_t i = 0; i < np && st == CS_OK; ++i) s->warm_params[i] = pnew[i] - s->warm_params[i]; /* dp */
    if (predict) st = follow_params(lk, nt, q, s->warm_params, err);
    if (st == CS_OK) st = cs_linkage_params_set(lk, pnew, err);
    if (st == CS_OK) {
        st = cs_newton_solve(nt, q, &rep, err);
        work[0] += rep.iterations, work[1] += rep.factorizations;
        if (st == CS_STALLED || st == CS_NOT_POSDEF) cs_error_clear(err), st = CS_OK;
    }
    cs_linkage_snapshot_destroy(&s->warm);
    cs_free(s->warm_params), s->warm_params = NULL;
    cs_free(q), cs_free(pnew);
    cs_newton_destroy(&nt);
    cs_deploy_step rec;
    if (st == CS_OK) st = start_record(s, &rec, err);
    rec.stable = rep.stable;
    if (st == CS_OK) st = remember(s, &rec, err);
    return st;
}

void cs_studio_deploy(cs_studio_session *s, const char *body, int64_t id, int64_t seq, cs_studio_stop stop,
                      void *stop_ctx_, cs_studio_reply *r)
{
    json_t *root = csi_studio_request_object(body, id, r);
    if (!root) return;
    double angle = NAN;
    json_t *a = json_object_get(root, "angle");
    if (json_is_number(a)) angle = json_number_value(a) * CS_DEG;
    json_decref(root);
    if (!(angle > 0 && angle < CS_PI)) {
        cs_studio_reply_error(r, 400, "invalid", id, "angle: expected a number of degrees in (0, 180)");
        return;
    }
    if (!s->lk) {
        cs_studio_reply_error(r, 404, "invalid", id, "no design loaded");
        return;
    }
    cs_error err;
    cs_error_clear(&err);
    int64_t work[2] = {0, 0};
    double t0 = cs_clock_seconds();
    /* after a planar edit: the new design's equilibrium at the previous design's deployed angle first,
     * from that deployed state, when it is nearer the target than every solved state */
    int from = nearest(s, angle);
    if (s->warm && fabs(s->warm_alpha - angle) < fabs(s->cache[from].alpha - angle)) {
        if (csi_studio_settle(s, work, &err) != CS_OK) {
            cs_studio_reply_error(r, err.status == CS_ERR_NOMEM ? 500 : 422, cs_status_name(err.status), id,
                                  "the edited design's equilibrium at %.6g deg: %s", s->warm_alpha / CS_DEG,
                                  err.message);
            return;
        }
        from = nearest(s, angle);
    }
    cs_linkage_snapshot_restore(s->cache[from].snap, s->lk);
    double from_alpha = s->cache[from].alpha, delta = angle - from_alpha;
    int steps = (int)ceil(fabs(delta) / s->step - 1e-9);
    cs_deploy_step rec;
    if (steps < 1) { /* already solved */
        memset(&rec, 0, sizeof rec);
        rec.alpha_bar = s->cache[from].alpha, rec.energy = cs_linkage_energy(s->lk, cs_linkage_state(s->lk), &rec.terms);
        rec.torque = s->cache[from].torque, rec.stable = s->cache[from].stable;
        s->deployed = from > 0, s->last = from;
        deploy_reply(s, &rec, s->cache[from].alpha, 0, work, cs_clock_seconds() - t0, id, r);
        return;
    }
    int64_t n = cs_linkage_nvars(s->lk);
    double *q = cs_malloc(sizeof(double) * (size_t)n);
    cs_deploy_step *recs = cs_calloc((size_t)steps, sizeof *recs);
    if (!q || !recs) {
        cs_free(q), cs_free(recs);
        cs_studio_reply_error(r, 500, "nomem", id, "out of memory");
        return;
    }
    memcpy(q, cs_linkage_state(s->lk), sizeof(double) * (size_t)n);
    stop_ctx sc = {stop, stop_ctx_, seq, false};
    cs_deploy_def def = cs_deploy_def_default();
    def.target_angle = angle;
    def.steps = steps;
    def.perturbation = cs_linkage_file_perturbation(s->file, 0);
    def.materials = cs_linkage_file_stress(s->file);
    def.progress = on_step, def.progress_ctx = &sc;
    cs_status st = cs_linkage_deploy(s->lk, q, &def, recs, &err);
    cs_free(q);
    s->deployed = true;
    if (sc.stopped) {
        cs_free(recs);
        cs_studio_reply_error(r, 409, "superseded", id, "deployment to %.6g deg stopped: a newer request came",
                              angle / CS_DEG);
        return;
    }
    if (st != CS_OK && st != CS_NOT_POSDEF) {
        cs_free(recs);
        cs_studio_reply_error(r, 422, cs_status_name(st), id, "deployment to %.6g deg from %.6g deg failed: %s",
                              angle / CS_DEG, s->cache[from].alpha / CS_DEG, err.message);
        return;
    }
    rec = recs[steps - 1];
    for (int k = 0; k < steps; ++k) work[0] += recs[k].iterations, work[1] += recs[k].factorizations;
    cs_free(recs);
    if (remember(s, &rec, &err) != CS_OK) {
        csi_studio_reply_status(r, &err, id);
        return;
    }
    deploy_reply(s, &rec, from_alpha, steps, work, cs_clock_seconds() - t0, id, r);
}

void cs_studio_flat(cs_studio_session *s, cs_studio_reply *r)
{
    char *copy = s->flat ? cs_strdup(s->flat) : NULL;
    if (!copy) {
        cs_studio_reply_error(r, s->flat ? 500 : 404, s->flat ? "nomem" : "invalid", -1,
                              s->flat ? "out of memory" : "no design loaded");
        return;
    }
    cs_studio_reply_free(r);
    reply_take(r, 200, copy, "application/json");
}

void cs_studio_history(cs_studio_session *s, cs_studio_reply *r)
{
    json_t *o = json_object();
    json_object_set_new(o, "revision", json_integer(s->revision));
    json_object_set_new(o, "history", s->lk ? history_json(s) : json_array());
    csi_studio_reply_json(r, o);
}

/* ---------------------------------------------------------------------------------- */
/* Exports */

/* Read the file written at path into the reply, then remove it. */
static void reply_file(const char *path, const char *type, cs_studio_reply *r)
{
    cs_error err;
    cs_error_clear(&err);
    size_t n = 0;
    char *data = cs_read_file(path, &n, &err);
    unlink(path);
    if (!data) {
        csi_studio_reply_status(r, &err, -1);
        return;
    }
    cs_studio_reply_free(r);
    r->http = 200, r->body = data, r->size = n, r->type = type;
}

static cs_status write_cut_svg(const cs_design_file *f, const char *path, cs_error *err)
{
    cs_cut_source src = {cs_design_file_def(f), cs_design_file_q(f), cs_design_file_families(f),
                         cs_design_file_beam_width(f)};
    cs_cut_def def = cs_cut_def_default();
    cs_cut_layout l;
    memset(&l, 0, sizeof l);
    cs_status st = cs_cut_build(&src, &def, &l, err);
    if (st == CS_OK) st = cs_cut_write_svg(&l, path, err);
    cs_cut_free(&l);
    return st;
}

/* The names of the linkage's rods as the cut files name the beams (cs_cut_beam.label: family
 * letter and number, "A1", "B3"), from the current design's cut layout (a design's rod r is its
 * curve r, cs_design_to_linkage_def); for a linkage, or when the layout cannot be made, the
 * same rule on the linkage's own families (segment info) and rod order. names: nrods × 24. */
static void rod_names(cs_studio_session *s, char (*names)[24], int *family)
{
    cs_linkage *lk = s->lk;
    int64_t nrods = cs_linkage_nrods(lk), count[2] = {0, 0};
    for (int64_t seg = 0, r = -1; seg < cs_linkage_nsegments(lk); ++seg) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, seg, &info);
        if (info.rod == r) continue;
        r = info.rod;
        int f = info.family == 1;
        family[r] = f;
        snprintf(names[r], 24, "%c%lld", 'A' + f, (long long)++count[f]);
    }
    cs_error err;
    const cs_design_file *d = csi_studio_design(s, &err);
    if (!d) return;
    cs_cut_source src = {cs_design_file_def(d), cs_design_file_q(d), cs_design_file_families(d), cs_design_file_beam_width(d)};
    cs_cut_def def = cs_cut_def_default();
    cs_cut_layout l;
    memset(&l, 0, sizeof l);
    if (cs_cut_build(&src, &def, &l, &err) == CS_OK && l.nbeams == nrods)
        for (int64_t b = 0; b < l.nbeams; ++b)
            if (l.beams[b].curve >= 0 && l.beams[b].curve < nrods) {
                snprintf(names[l.beams[b].curve], 24, "%s", l.beams[b].label);
                family[l.beams[b].curve] = l.beams[b].family;
            }
    cs_cut_free(&l);
}

/* GET /api/export/beams.json: every beam's centreline (its segments' rod vertices in order, the
 * joint edge two segments share once) and every joint, of the last deployed state (the start one
 * before a deployment), for the .3dm export (web/src/rhino.js, web/tools/export_3dm.mjs). */
static void beams_json(cs_studio_session *s, cs_studio_reply *r)
{
    cs_linkage *lk = s->lk;
    int64_t nrods = cs_linkage_nrods(lk);
    char (*names)[24] = cs_calloc((size_t)nrods + 1, sizeof *names);
    int *family = cs_calloc((size_t)nrods + 1, sizeof *family);
    if (!names || !family) {
        cs_free(names), cs_free(family);
        cs_studio_reply_error(r, 500, "nomem", -1, "out of memory");
        return;
    }
    rod_names(s, names, family);
    json_t *o = json_object(), *beams = json_array(), *pts = NULL;
    for (int64_t seg = 0, rod = -1; seg < cs_linkage_nsegments(lk); ++seg) {
        cs_linkage_segment_info info;
        cs_linkage_segment(lk, seg, &info);
        const double *x = cs_linkage_segment_state(lk, seg);
        int64_t nv = cs_rod_nvertices(cs_linkage_segment_rod(lk, seg)), from = 0;
        if (info.rod != rod) {
            rod = info.rod, pts = json_array();
            json_array_append_new(beams, json_pack("{sssisIso}", "name", names[rod], "family", family[rod], "rod",
                                                   (json_int_t)rod, "points", pts));
        } else {
            from = 2; /* the joint edge the previous segment ends with */
        }
        for (int64_t i = 3 * from; i < 3 * nv; ++i) json_array_append_new(pts, csi_studio_num(x[i]));
    }
    json_t *joints = json_array();
    for (int64_t j = 0; j < cs_linkage_njoints(lk); ++j) {
        const double *p = cs_linkage_state(lk) + cs_linkage_joint_var(lk, j) + CS_LINKAGE_P;
        json_array_append_new(joints, json_pack("{sIs[ooo]}", "id", (json_int_t)j, "position", csi_studio_num(p[0]),
                                                csi_studio_num(p[1]), csi_studio_num(p[2])));
    }
    cs_free(names), cs_free(family);
    json_object_set_new(o, "format", json_string("cshell.studio-beams/1"));
    json_object_set_new(o, "revision", json_integer(s->revision));
    json_object_set_new(o, "state", json_string(s->deployed ? "deployed" : "start"));
    json_object_set_new(o, "angle_deg", csi_studio_num(cs_linkage_state(lk)[cs_linkage_average_angle_index(lk)] / CS_DEG));
    json_object_set_new(o, "units", json_string("m"));
    json_object_set_new(o, "beams", beams);
    json_object_set_new(o, "joint_points", joints);
    csi_studio_reply_json(r, o);
}

void cs_studio_export(cs_studio_session *s, const char *name, cs_studio_reply *r)
{
    if (!s->lk) {
        cs_studio_reply_error(r, 404, "invalid", -1, "no design loaded");
        return;
    }
    if (strcmp(name, "design.json") == 0) {
        cs_studio_get_design(s, r);
        return;
    }
    if (strcmp(name, "beams.json") == 0) {
        beams_json(s, r);
        return;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", s->tmpdir, name);
    cs_error err;
    cs_error_clear(&err);
    cs_status st;
    if (strcmp(name, "deployed.obj") == 0) {
        if (!s->deployed) {
            cs_studio_reply_error(r, 404, "invalid", -1, "nothing deployed yet (POST /api/deploy first)");
            return;
        }
        st = cs_export_linkage_mesh(path, s->lk, NULL, cs_linkage_file_section(s->file), NULL, &err);
        if (st == CS_OK) reply_file(path, "model/obj", r);
    } else if (strcmp(name, "cut.svg") == 0) {
        const cs_design_file *d = csi_studio_design(s, &err);
        if (!d && err.status) {
            csi_studio_reply_status(r, &err, -1);
            return;
        }
        if (!d) {
            cs_studio_reply_error(r, 404, "invalid", -1, "cut files need a design (cshell.design/1), not a linkage");
            return;
        }
        st = write_cut_svg(d, path, &err);
        if (st == CS_OK) reply_file(path, "image/svg+xml", r);
    } else {
        cs_studio_reply_error(r, 404, "invalid", -1, "unknown export '%s' (design.json, deployed.obj, cut.svg, beams.json)", name);
        return;
    }
    if (st != CS_OK) csi_studio_reply_status(r, &err, -1);
}
