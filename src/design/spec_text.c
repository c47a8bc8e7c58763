/* The key=value items of edit and option specs, and the text buffer of their formatting
 * (src/design/spec_text.h). */
#include "design/spec_text.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void csi_spec_key_list(const char *const *keys, char *buf, size_t size)
{
    buf[0] = '\0';
    for (int i = 0; keys[i]; ++i) {
        size_t m = strlen(buf);
        snprintf(buf + m, size - m, "%s%s", i ? ", " : "", keys[i]);
    }
}

int csi_spec_kind(const char *spec, const char *const *names, int nnames, const char **body, cs_error *err)
{
    const char *colon = strchr(spec, ':');
    size_t klen = colon ? (size_t)(colon - spec) : strlen(spec);
    *body = colon ? colon + 1 : NULL;
    for (int k = 0; k < nnames; ++k)
        if (strlen(names[k]) == klen && strncmp(spec, names[k], klen) == 0) return k;
    char list[200];
    list[0] = '\0';
    for (int k = 0; k < nnames; ++k) {
        size_t m = strlen(list);
        snprintf(list + m, sizeof list - m, "%s%s", k ? ", " : "", names[k]);
    }
    cs_error_set(err, CS_ERR_INVALID, "unknown edit '%.*s' (edits: %s)", (int)klen, spec, list);
    return -1;
}

/* The end of the value that starts at v: the next comma, or with lists the first comma followed
 * by a piece with '=' before its own comma (a piece without '=' continues the value). */
static char *value_end(char *v, csi_spec_syntax syntax)
{
    if (syntax == CSI_SPEC_SINGLE) {
        char *c = strchr(v, ',');
        return c ? c : v + strlen(v);
    }
    for (char *end = v;;) {
        char *c = strchr(end, ',');
        if (!c) return end + strlen(end);
        char *next_eq = strchr(c + 1, '='), *next_comma = strchr(c + 1, ',');
        if (next_eq && (!next_comma || next_eq < next_comma)) return c;
        end = c + 1;
    }
}

static int key_index(const char *const *keys, const char *key)
{
    for (int i = 0; keys[i]; ++i)
        if (!strcmp(key, keys[i])) return i;
    return -1;
}

/* One item at *p (a terminated copy); *p advances past it and its comma. */
static cs_status one_item(char **p, csi_spec_syntax syntax, const char *kind, const char *const *keys, const char *list,
                          bool *seen, csi_spec_item_fn fn, void *ctx, cs_error *err)
{
    char *eq = strchr(*p, '='), *comma = strchr(*p, ',');
    if (!eq || (comma && comma < eq)) {
        size_t n = comma ? (size_t)(comma - *p) : strlen(*p);
        return cs_error_set(err, CS_ERR_INVALID, "'%.*s' is not key=value (keys: %s)", (int)n, *p, list);
    }
    *eq = '\0';
    char *key = *p, *val = eq + 1, *end = value_end(val, syntax);
    bool last = *end == '\0';
    *end = '\0';
    *p = last ? end : end + 1;
    int ki = key_index(keys, key);
    if (ki < 0) return cs_error_set(err, CS_ERR_INVALID, "unknown key '%s' for %s (keys: %s)", key, kind, list);
    if (seen[ki]) return cs_error_set(err, CS_ERR_INVALID, "key '%s' given twice", key);
    if (syntax == CSI_SPEC_LISTS && !*val) return cs_error_set(err, CS_ERR_INVALID, "key '%s' has no value", key);
    seen[ki] = true;
    return fn(ctx, ki, val, err);
}

cs_status csi_spec_items(const char *body, csi_spec_syntax syntax, const char *kind, const char *const *keys,
                         bool *seen, csi_spec_item_fn fn, void *ctx, cs_error *err)
{
    char list[200];
    csi_spec_key_list(keys, list, sizeof list);
    if (!body) return CS_OK;
    if (syntax == CSI_SPEC_LISTS && !*body)
        return cs_error_set(err, CS_ERR_INVALID, "nothing after ':' (keys: %s)", list);
    char *buf = cs_strdup(body);
    if (!buf) return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    cs_status st = CS_OK;
    for (char *p = buf; st == CS_OK && *p;) st = one_item(&p, syntax, kind, keys, list, seen, fn, ctx, err);
    cs_free(buf);
    return st;
}

void csi_text_add(csi_text *t, const char *fmt, ...)
{
    if (t->failed) return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0 || t->len + (size_t)n + 1 > t->cap) {
        size_t cap = 2 * (t->len + (size_t)(n < 0 ? 0 : n) + 1) + 64;
        char *s = n < 0 ? NULL : cs_realloc(t->s, cap);
        if (!s) {
            t->failed = true;
            return;
        }
        t->s = s, t->cap = cap;
    }
    va_start(ap, fmt);
    vsnprintf(t->s + t->len, t->cap - t->len, fmt, ap);
    va_end(ap);
    t->len += (size_t)n;
}

void csi_text_number(csi_text *t, double v)
{
    char buf[40];
    for (int digits = 15; digits <= 17; ++digits) {
        snprintf(buf, sizeof buf, "%.*g", digits, v);
        if (strtod(buf, NULL) == v) break;
    }
    csi_text_add(t, "%s", buf);
}
