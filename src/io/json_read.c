/* Strict JSON reading with path-named errors (see json_read.h). */
#include "io/json_read.h"

#include "cshell/io.h"

#include <inttypes.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static pthread_once_t json_alloc_once = PTHREAD_ONCE_INIT;

/* While this thread parses (csi_json_parse): every allocation after a failed one fails too. */
static _Thread_local bool parsing, parse_failed;

static void *json_alloc(size_t size)
{
    if (parsing && parse_failed) return NULL;
    void *p = cs_malloc(size);
    if (!p && parsing) parse_failed = true;
    return p;
}

static void json_alloc_set(void) { json_set_alloc_funcs(json_alloc, cs_free); }

void csi_json_use_allocator(void) { pthread_once(&json_alloc_once, json_alloc_set); }

char *csi_json_dump(json_t *root, size_t flags, uint64_t failures, const char *what, cs_error *err)
{
    char *text = root ? json_dumps(root, flags) : NULL;
    json_decref(root);
    if (text && cs_alloc_stats_get().failures != failures) {
        cs_free(text);
        text = NULL;
    }
    if (!text) cs_error_set(err, CS_ERR_NOMEM, "%s: out of memory", what);
    return text;
}

void csi_json_init(csi_json_reader *r, const char *source, cs_error *err)
{
    r->source = source ? source : "(input)";
    r->path[0] = '\0';
    r->len = 0;
    r->err = err;
}

/* Raw length of the longest token of a JSON text (strings with their quotes and escapes; numbers
 * and words as runs between structural characters and blanks). */
static size_t longest_token(const char *s)
{
    size_t best = 0;
    while (*s) {
        const char *t = s;
        if (*s == '"') {
            for (++s; *s && *s != '"'; ++s)
                if (*s == '\\' && s[1]) ++s;
            if (*s) ++s;
        } else if (strchr("{}[],: \t\r\n", *s)) {
            ++s;
            continue;
        } else {
            while (*s && !strchr("{}[],:\" \t\r\n", *s)) ++s;
        }
        if ((size_t)(s - t) > best) best = (size_t)(s - t);
    }
    return best;
}

/* The text as the second element of an array whose first element is a string of pad 'x's:
 * ["xx…x",<text>] for json_load_callback. */
typedef struct padded_text {
    const char *text;
    size_t pad, pos, len; /* pos runs over the whole padded text, of length len */
} padded_text;

static size_t padded_read(void *buffer, size_t buflen, void *data)
{
    padded_text *p = data;
    char *out = buffer;
    size_t n = 0;
    for (; n < buflen && p->pos < p->len; ++n, ++p->pos) {
        size_t i = p->pos;
        if (i == 0) out[n] = '[';
        else if (i == 1 || i == p->pad + 2) out[n] = '"';
        else if (i < p->pad + 2) out[n] = 'x';
        else if (i == p->pad + 3) out[n] = ',';
        else if (i + 1 < p->len) out[n] = p->text[i - (p->pad + 4)];
        else out[n] = ']';
    }
    return n;
}

/* Parse the padded text p, else text, with every allocation after a failed one failing too;
 * *oom: an allocation failed (nothing is returned then). */
static json_t *guarded_parse(const char *text, padded_text *p, json_error_t *je, bool *oom)
{
    parsing = true, parse_failed = false;
    json_t *root = p ? json_load_callback(padded_read, p, JSON_REJECT_DUPLICATES, je)
                     : json_loads(text, JSON_REJECT_DUPLICATES, je);
    parsing = false;
    *oom = parse_failed;
    if (*oom) {
        json_decref(root);
        root = NULL;
    }
    return root;
}

json_t *csi_json_parse(csi_json_reader *r, const char *text)
{
    csi_json_use_allocator();
    /* jansson's lexer keeps the current token's text in one buffer, grown when a longer token
     * comes, and ignores a failed growth (lex_save): a character is lost, and the lexer then fails
     * an assertion (an unsaved character popped back, an escape cut short) or reads past the
     * token. So the text is first parsed behind a string longer than any of its tokens: the
     * buffer reaches its final size on that string, where a lost character is harmless because
     * every allocation after a failed one fails too (guarded_parse), and a parse that saw a
     * failure is out of memory. Duplicate keys would silently drop one of two values: rejected. */
    json_error_t je;
    bool oom = false;
    size_t pad = longest_token(text) + 1;
    padded_text p = {text, pad, 0, pad + 5 + strlen(text)};
    json_t *all = guarded_parse(NULL, &p, &je, &oom), *root = json_array_get(all, 1);
    if (root && json_array_size(all) == 2 && (json_is_object(root) || json_is_array(root))) {
        json_incref(root);
        json_decref(all);
        return root;
    }
    json_decref(all);
    /* not one object or array (or out of memory): the text alone gives jansson's own message */
    root = oom ? NULL : guarded_parse(text, NULL, &je, &oom);
    if (oom)
        cs_error_set(r->err, CS_ERR_NOMEM, "%s: out of memory while parsing", r->source);
    else if (!root)
        cs_error_set(r->err, CS_ERR_PARSE, "%s: line %d, column %d: %s", r->source, je.line,
                     je.column, je.text);
    return root;
}

static size_t jr_append(csi_json_reader *r, const char *fmt, const char *key, size_t index)
{
    size_t mark = r->len;
    size_t room = sizeof r->path - r->len;
    int n = key ? snprintf(r->path + r->len, room, fmt, key)
                : snprintf(r->path + r->len, room, fmt, index);
    if (n > 0) r->len = (size_t)n < room ? r->len + (size_t)n : sizeof r->path - 1;
    return mark;
}

size_t csi_json_push_key(csi_json_reader *r, const char *key)
{
    return jr_append(r, r->len ? ".%s" : "%s", key, 0);
}

size_t csi_json_push_index(csi_json_reader *r, size_t i) { return jr_append(r, "[%zu]", NULL, i); }

void csi_json_pop(csi_json_reader *r, size_t mark)
{
    r->len = mark;
    r->path[mark] = '\0';
}

cs_status csi_json_each(csi_json_reader *r, const json_t *arr, const char *key, csi_json_item_fn item, void *ctx)
{
    cs_status st = CS_OK;
    size_t mark = csi_json_push_key(r, key);
    for (size_t k = 0; k < json_array_size(arr) && st == CS_OK; ++k) {
        size_t m = csi_json_push_index(r, k);
        st = item(r, json_array_get(arr, k), (int64_t)k, ctx);
        csi_json_pop(r, m);
    }
    csi_json_pop(r, mark);
    return st;
}

static cs_status jr_vfail(csi_json_reader *r, cs_status st, const char *fmt, va_list ap)
{
    char msg[CS_ERROR_MSG_LEN];
    vsnprintf(msg, sizeof msg, fmt, ap);
    if (r->len) return cs_error_set(r->err, st, "%s: %s: %s", r->source, r->path, msg);
    return cs_error_set(r->err, st, "%s: %s", r->source, msg);
}

cs_status csi_json_fail(csi_json_reader *r, cs_status st, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    cs_status out = jr_vfail(r, st, fmt, ap);
    va_end(ap);
    return out;
}

cs_status csi_json_fail_key(csi_json_reader *r, const char *key, cs_status st, const char *fmt, ...)
{
    size_t mark = csi_json_push_key(r, key);
    va_list ap;
    va_start(ap, fmt);
    cs_status out = jr_vfail(r, st, fmt, ap);
    va_end(ap);
    csi_json_pop(r, mark);
    return out;
}

const char *csi_json_type_name(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER:
    case JSON_REAL: return "a number";
    case JSON_TRUE:
    case JSON_FALSE: return "a boolean";
    case JSON_NULL: return "null";
    }
    return "an unknown value";
}

static cs_status jr_expect(csi_json_reader *r, const json_t *v, bool ok, const char *what)
{
    if (ok) return CS_OK;
    return csi_json_fail(r, CS_ERR_PARSE, "expected %s, got %s", what, csi_json_type_name(v));
}

/* Edit distance of two short keys, for "did you mean" hints on typos. */
static size_t jr_distance(const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b);
    if (na > 63 || nb > 63) return SIZE_MAX;
    size_t row[64];
    for (size_t j = 0; j <= nb; ++j) row[j] = j;
    for (size_t i = 1; i <= na; ++i) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= nb; ++j) {
            size_t up = row[j];
            size_t best = diag + (a[i - 1] != b[j - 1]);
            if (up + 1 < best) best = up + 1;
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[nb];
}

static cs_status jr_unknown_key(csi_json_reader *r, const char *key, const char *const *allowed)
{
    const char *near = NULL;
    size_t best = 3; /* at most two edits count as a typo */
    char list[256] = "";
    size_t used = 0;
    for (const char *const *a = allowed; *a; ++a) {
        size_t d = jr_distance(key, *a);
        if (d < best) {
            best = d;
            near = *a;
        }
        int n = snprintf(list + used, sizeof list - used, "%s%s", a == allowed ? "" : ", ", *a);
        if (n > 0 && (size_t)n < sizeof list - used) used += (size_t)n;
    }
    if (near) return csi_json_fail_key(r, key, CS_ERR_PARSE, "unknown key (did you mean '%s'?)", near);
    return csi_json_fail_key(r, key, CS_ERR_PARSE, "unknown key (allowed: %s)", list);
}

cs_status csi_json_check_object(csi_json_reader *r, const json_t *obj, const char *const *allowed)
{
    cs_status st = jr_expect(r, obj, json_is_object(obj), "an object");
    if (st != CS_OK || !allowed) return st;
    const char *key;
    json_t *value;
    json_object_foreach ((json_t *)obj, key, value) {
        const char *const *a = allowed;
        while (*a && strcmp(*a, key) != 0) ++a;
        if (!*a) return jr_unknown_key(r, key, allowed);
    }
    return CS_OK;
}

cs_status csi_json_as_number(csi_json_reader *r, const json_t *v, double *out)
{
    cs_status st = jr_expect(r, v, json_is_number(v), "a number");
    if (st != CS_OK) return st;
    double x = json_number_value(v);
    /* JSON cannot spell NaN or Inf, but huge literals overflow to Inf */
    if (!isfinite(x)) return csi_json_fail(r, CS_ERR_INVALID, "must be a finite number");
    *out = x;
    return CS_OK;
}

cs_status csi_json_as_vector(csi_json_reader *r, const json_t *v, int n, double *out)
{
    cs_status st = jr_expect(r, v, json_is_array(v), "an array");
    if (st != CS_OK) return st;
    if (json_array_size(v) != (size_t)n)
        return csi_json_fail(r, CS_ERR_INVALID, "expected %d numbers, got %zu", n, json_array_size(v));
    for (int i = 0; i < n && st == CS_OK; ++i) {
        size_t mark = csi_json_push_index(r, (size_t)i);
        st = csi_json_as_number(r, json_array_get(v, (size_t)i), &out[i]);
        csi_json_pop(r, mark);
    }
    return st;
}

cs_status csi_json_as_points(csi_json_reader *r, const json_t *v, int dim, int64_t min_count, double **out,
                          int64_t *count)
{
    *out = NULL;
    cs_status st = jr_expect(r, v, json_is_array(v), "an array");
    if (st != CS_OK) return st;
    int64_t n = (int64_t)json_array_size(v);
    if (n < min_count)
        return csi_json_fail(r, CS_ERR_INVALID, "needs at least %" PRId64 " points, got %" PRId64,
                          min_count, n);
    double *p = cs_malloc((size_t)(n > 0 ? n : 1) * (size_t)dim * sizeof *p);
    if (!p) return csi_json_fail(r, CS_ERR_NOMEM, "out of memory");
    for (int64_t i = 0; i < n && st == CS_OK; ++i) {
        size_t mark = csi_json_push_index(r, (size_t)i);
        st = csi_json_as_vector(r, json_array_get(v, (size_t)i), dim, p + i * dim);
        csi_json_pop(r, mark);
    }
    if (st != CS_OK) {
        cs_free(p);
        return st;
    }
    *out = p;
    *count = n;
    return CS_OK;
}

/* A check applied to a value found under a key (with the key pushed on the path). */
typedef cs_status (*jr_check_fn)(csi_json_reader *r, const json_t *v, void *out, const void *arg);

static cs_status jr_key(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                           jr_check_fn check, void *out, const void *arg)
{
    const json_t *v = json_object_get(obj, key);
    if (!v) {
        if (!required) return CS_OK;
        return csi_json_fail_key(r, key, CS_ERR_PARSE, "required field is missing");
    }
    size_t mark = csi_json_push_key(r, key);
    cs_status st = check(r, v, out, arg);
    csi_json_pop(r, mark);
    return st;
}

static cs_status jr_check_object_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    (void)arg;
    cs_status st = jr_expect(r, v, json_is_object(v), "an object");
    if (st == CS_OK) *(const json_t **)out = v;
    return st;
}

static cs_status jr_check_array_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    (void)arg;
    cs_status st = jr_expect(r, v, json_is_array(v), "an array");
    if (st == CS_OK) *(const json_t **)out = v;
    return st;
}

static cs_status jr_check_string_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    (void)arg;
    cs_status st = jr_expect(r, v, json_is_string(v), "a string");
    if (st == CS_OK) *(const char **)out = json_string_value(v);
    return st;
}

static cs_status jr_check_number_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    (void)arg;
    return csi_json_as_number(r, v, out);
}

static cs_status jr_check_positive_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    (void)arg;
    double x = 0;
    cs_status st = csi_json_as_number(r, v, &x);
    if (st != CS_OK) return st;
    if (!(x > 0)) return csi_json_fail(r, CS_ERR_INVALID, "must be > 0, got %g", x);
    *(double *)out = x;
    return CS_OK;
}

static cs_status jr_check_integer_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    const int64_t *range = arg;
    cs_status st = jr_expect(r, v, json_is_integer(v), "an integer");
    if (st != CS_OK) return st;
    int64_t x = (int64_t)json_integer_value(v);
    if (x < range[0] || x > range[1])
        return csi_json_fail(r, CS_ERR_INVALID, "%" PRId64 " is outside [%" PRId64 ", %" PRId64 "]", x,
                          range[0], range[1]);
    *(int64_t *)out = x;
    return CS_OK;
}

static cs_status jr_check_bool_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    (void)arg;
    cs_status st = jr_expect(r, v, json_is_boolean(v), "a boolean");
    if (st == CS_OK) *(bool *)out = json_is_true(v);
    return st;
}

static cs_status jr_check_vector_value(csi_json_reader *r, const json_t *v, void *out, const void *arg)
{
    return csi_json_as_vector(r, v, *(const int *)arg, out);
}

cs_status csi_json_object(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                       const json_t **out)
{
    return jr_key(r, obj, key, required, jr_check_object_value, out, NULL);
}

cs_status csi_json_array(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                      const json_t **out)
{
    return jr_key(r, obj, key, required, jr_check_array_value, out, NULL);
}

cs_status csi_json_string(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                       const char **out)
{
    return jr_key(r, obj, key, required, jr_check_string_value, out, NULL);
}

cs_status csi_json_number(csi_json_reader *r, const json_t *obj, const char *key, bool required, double *out)
{
    return jr_key(r, obj, key, required, jr_check_number_value, out, NULL);
}

cs_status csi_json_positive(csi_json_reader *r, const json_t *obj, const char *key, bool required, double *out)
{
    return jr_key(r, obj, key, required, jr_check_positive_value, out, NULL);
}

cs_status csi_json_integer(csi_json_reader *r, const json_t *obj, const char *key, bool required, int64_t lo,
                        int64_t hi, int64_t *out)
{
    const int64_t range[2] = {lo, hi};
    return jr_key(r, obj, key, required, jr_check_integer_value, out, range);
}

cs_status csi_json_index(csi_json_reader *r, const json_t *obj, const char *key, int64_t *out)
{
    cs_status st = csi_json_integer(r, obj, key, true, -INT64_MAX / 16, INT64_MAX / 16, out);
    if (st == CS_OK && *out < 0) st = csi_json_fail_key(r, key, CS_ERR_INVALID, "%lld is not an index (>= 0)", (long long)*out);
    return st;
}

cs_status csi_json_bool(csi_json_reader *r, const json_t *obj, const char *key, bool required, bool *out)
{
    return jr_key(r, obj, key, required, jr_check_bool_value, out, NULL);
}

cs_status csi_json_vector(csi_json_reader *r, const json_t *obj, const char *key, bool required, int n,
                       double *out)
{
    return jr_key(r, obj, key, required, jr_check_vector_value, out, &n);
}

void *csi_json_read_text(const char *text, const char *source, const char *fallback, csi_json_doc_fn read,
                         cs_error *err)
{
    const char *src = source ? source : fallback;
    if (!text) {
        cs_error_set(err, CS_ERR_INVALID, "%s: text is NULL", src);
        return NULL;
    }
    csi_json_use_allocator();
    csi_json_reader r;
    csi_json_init(&r, src, err);
    json_t *root = csi_json_parse(&r, text);
    if (!root) return NULL;
    void *out = read(&r, root);
    json_decref(root);
    return out;
}

void *csi_json_read_path(const char *path, const char *what, csi_json_doc_fn read, cs_error *err)
{
    if (!path) {
        cs_error_set(err, CS_ERR_INVALID, "%s: path is NULL", what);
        return NULL;
    }
    char *text = cs_read_file(path, NULL, err);
    if (!text) return NULL;
    void *out = csi_json_read_text(text, path, path, read, err);
    cs_free(text);
    return out;
}
