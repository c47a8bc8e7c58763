/* Status codes, error reports, the monotonic clock and assertions (see include/cshell/base.h).
 * The allocator: alloc.c. */
#include "cshell/base.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

void cs_error_clear(cs_error *err)
{
    if (!err) return;
    err->status = CS_OK;
    err->message[0] = '\0';
}

cs_status cs_error_set(cs_error *err, cs_status status, const char *fmt, ...)
{
    if (!err) return status;
    err->status = status;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    /* Reports are one line: names and excerpts quoted from input files may hold line breaks
     * or other control characters, which would split the line or garble a terminal. */
    for (char *c = err->message; *c; ++c)
        if ((unsigned char)*c < 0x20 || *c == 0x7f) *c = isspace((unsigned char)*c) ? ' ' : '?';
    return status;
}

const char *cs_status_name(cs_status status)
{
    switch (status) {
    case CS_OK: return "ok";
    case CS_NOT_CONVERGED: return "not_converged";
    case CS_STALLED: return "stalled";
    case CS_NOT_POSDEF: return "not_positive_definite";
    case CS_ERR_INVALID: return "invalid";
    case CS_ERR_NOMEM: return "out_of_memory";
    case CS_ERR_NUMERIC: return "numeric";
    case CS_ERR_IO: return "io";
    case CS_ERR_PARSE: return "parse";
    case CS_ERR_BACKEND: return "backend";
    }
    return "unknown";
}

/* Branch-free over blocks (an exponent of all ones is Inf or NaN), so the compiler can vectorize
 * it: the Newton solver checks every Hessian, 2% of a deployment with the isfinite loop. */
bool cs_all_finite(const double *v, size_t n)
{
    enum { BLOCK = 256 };
    for (size_t i0 = 0; i0 < n; i0 += BLOCK) {
        size_t i1 = n - i0 < BLOCK ? n : i0 + BLOCK;
        uint64_t bad = 0;
        for (size_t i = i0; i < i1; ++i) {
            uint64_t b;
            memcpy(&b, v + i, sizeof b);
            bad |= (~b & 0x7ff0000000000000ULL) == 0;
        }
        if (bad) return false;
    }
    return true;
}

double cs_xy_bounds(int64_t n, const double *p, int64_t stride, double lo[2], double hi[2])
{
    double l[2] = {INFINITY, INFINITY}, h[2] = {-INFINITY, -INFINITY};
    for (int64_t k = 0; k < n; ++k)
        for (int c = 0; c < 2; ++c) l[c] = fmin(l[c], p[k * stride + c]), h[c] = fmax(h[c], p[k * stride + c]);
    if (lo) lo[0] = l[0], lo[1] = l[1];
    if (hi) hi[0] = h[0], hi[1] = h[1];
    return n > 0 ? hypot(h[0] - l[0], h[1] - l[1]) : 0.0;
}

const char *cs_version(void) { return "0.1.0"; }

double cs_clock_seconds(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void cs_assert_fail(const char *cond, const char *file, int line)
{
    fprintf(stderr, "cshell: %s:%d: assertion failed: %s\n", file, line, cond);
    fflush(stderr);
    abort();
}

/* s[0..n) copied into buf (size bytes) or, when longer, into a new block; NULL when out of
 * memory. strtod and strtoll need a terminated text, and s is often a piece of a longer one. */
static char *terminated(const char *s, size_t n, char *buf, size_t size)
{
    char *t = n < size ? buf : cs_malloc(n + 1);
    if (t) memcpy(t, s, n), t[n] = '\0';
    return t;
}

bool cs_parse_double(const char *s, size_t n, double *out)
{
    char buf[64];
    char *t = n > 0 ? terminated(s, n, buf, sizeof buf) : NULL;
    if (!t) return false;
    char *end = NULL;
    errno = 0;
    double v = strtod(t, &end);
    bool ok = end != t && *end == '\0' && errno != ERANGE && isfinite(v);
    if (t != buf) cs_free(t);
    if (ok) *out = v;
    return ok;
}

bool cs_parse_int64(const char *s, size_t n, int64_t lo, int64_t hi, int64_t *out)
{
    char buf[32];
    char *t = n > 0 ? terminated(s, n, buf, sizeof buf) : NULL;
    if (!t) return false;
    char *end = NULL;
    errno = 0;
    long long v = strtoll(t, &end, 10);
    bool ok = end != t && *end == '\0' && errno != ERANGE && v >= lo && v <= hi;
    if (t != buf) cs_free(t);
    if (ok) *out = (int64_t)v;
    return ok;
}

bool cs_parse_double_list(const char *s, double *v, int64_t max, int64_t *n)
{
    *n = 0;
    for (const char *p = s;;) {
        const char *c = strchr(p, ',');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (*n >= max || !cs_parse_double(p, len, &v[*n])) return false;
        ++*n;
        if (!c) return true;
        p = c + 1;
    }
}
