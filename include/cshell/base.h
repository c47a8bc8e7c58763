/* cshell — base types shared by every module: status codes and error reports, constants,
 * a monotonic clock, the allocator and assertions.
 *
 * Design note: numerical outcomes (not converged, indefinite Hessian, stalled
 * line search) are positive statuses, not errors, so callers can decide what to
 * do; negative statuses are fatal (invalid input, out of memory, I/O, backend).
 * Every public function that can fail takes a `cs_error *` as its last argument
 * (may be NULL) and fills it with the status and one human-readable line. */
#ifndef CSHELL_BASE_H
#define CSHELL_BASE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cs_status {
    CS_OK = 0,
    /* warnings: a result exists but the caller must look at it */
    CS_NOT_CONVERGED = 1, /* iteration limit reached before the tolerance */
    CS_STALLED = 2,       /* line search could not decrease the energy */
    CS_NOT_POSDEF = 3,    /* matrix not positive definite (factorization or Hessian) */
    /* errors */
    CS_ERR_INVALID = -1, /* invalid input: bad value, dimension, NULL, NaN */
    CS_ERR_NOMEM = -2,   /* allocation failed */
    CS_ERR_NUMERIC = -3, /* numerical breakdown (NaN energy, singular system) */
    CS_ERR_IO = -4,      /* file could not be read or written */
    CS_ERR_PARSE = -5,   /* malformed input file */
    CS_ERR_BACKEND = -6  /* an external library (CHOLMOD, cairo) failed */
} cs_status;

#define CS_ERROR_MSG_LEN 512

/* An error report: the status and one line naming what went wrong. */
typedef struct cs_error {
    cs_status status;
    char message[CS_ERROR_MSG_LEN];
} cs_error;

/* Reset an error report to CS_OK with an empty message. */
void cs_error_clear(cs_error *err);
/* Record status and a printf-style message, one line (control characters in it become spaces or
 * '?'); no-op when err is NULL; returns status. */
cs_status cs_error_set(cs_error *err, cs_status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Short lowercase name of a status ("ok", "not_converged", "invalid", ...). */
const char *cs_status_name(cs_status status);
/* True when every entry of v[0..n) is finite. */
bool cs_all_finite(const double *v, size_t n);
/* The xy bounding box of n points (x, y) = (p[k stride], p[k stride + 1]) into lo and hi (either may
 * be NULL); returns its diagonal (0 without points). */
double cs_xy_bounds(int64_t n, const double *p, int64_t stride, double lo[2], double hi[2]);

/* ---- Strict text to numbers (options, edit specs): the whole text must be the number ---- */

/* s[0..n) as a finite double (strtod syntax); false for anything else (trailing characters,
 * an empty text, overflow or underflow, Inf, NaN). */
bool cs_parse_double(const char *s, size_t n, double *out);
/* s[0..n) as a decimal integer (strtoll syntax) in [lo, hi]; false otherwise. */
bool cs_parse_int64(const char *s, size_t n, int64_t lo, int64_t hi, int64_t *out);
/* The comma-separated numbers of the NUL-terminated s, each by cs_parse_double, into v (at most
 * max); *n gets the count. False when one is not a number or there are more than max. */
bool cs_parse_double_list(const char *s, double *v, int64_t max, int64_t *n);

/* Library version string, e.g. "0.1.0". */
const char *cs_version(void);

/* π, and one degree in radians (angles in files and options are in degrees). */
#define CS_PI 3.14159265358979323846
#define CS_DEG (CS_PI / 180.0)

/* Seconds on a monotonic clock (CLOCK_MONOTONIC) since an arbitrary origin: for timings. */
double cs_clock_seconds(void);

/* ---- Allocation ----------------------------------------------------------------------
 * Every allocation of the library (and of the cshell tool) goes through cs_malloc, cs_calloc,
 * cs_realloc and cs_free, and so does jansson's, which the library points at them
 * (json_set_alloc_funcs) before its first JSON call; CHOLMOD and cairo keep their own. Memory
 * the library hands out (text, arrays of caller-owned structs) is released with cs_free or the
 * matching cs_xxx_free. Each block carries a 16-byte header in front holding its size, so that
 * frees are counted in bytes (and jansson, whose free gets no size, can use them); blocks stay
 * 16-byte aligned when the allocator's are.
 *
 * The allocator is process-wide state (like Box2D's b2SetAllocator): set it before any other
 * call of the library, and never while other threads use the library. A block must be freed
 * under the allocator that made it (or by one that frees the same way). The counters are
 * atomic, so they stay exact under threads. */

/* A caller-supplied allocator: every function gets ctx. alloc and free are required; realloc
 * may be NULL (then alloc, copy, free). Blocks must be aligned to 16 bytes. */
typedef struct cs_allocator {
    void *(*alloc)(void *ctx, size_t size);
    void *(*realloc)(void *ctx, void *p, size_t size);
    void (*free)(void *ctx, void *p);
    void *ctx;
} cs_allocator;

/* Use a (copied); NULL restores the default (malloc, realloc, free). */
void cs_set_allocator(const cs_allocator *a);
/* size bytes (cs_malloc(0) gives a valid block), or NULL when out of memory. */
void *cs_malloc(size_t size);
/* n × size zeroed bytes, or NULL (also when n × size overflows). */
void *cs_calloc(size_t n, size_t size);
/* Resize p (NULL: like cs_malloc) to size bytes; NULL on failure, p then untouched. */
void *cs_realloc(void *p, size_t size);
/* Free a block of cs_malloc, cs_calloc, cs_realloc or cs_strdup (NULL: nothing). */
void cs_free(void *p);
/* Copy of s in a new block, or NULL. */
char *cs_strdup(const char *s);

/* Allocation counters since the start of the process. */
typedef struct cs_alloc_stats {
    size_t bytes;      /* bytes in live blocks (without headers) */
    size_t peak_bytes; /* the largest value bytes has had */
    uint64_t blocks;   /* live blocks */
    uint64_t calls;    /* calls of cs_malloc, cs_calloc, cs_realloc, cs_strdup */
    uint64_t failures; /* of those, the ones that returned NULL */
} cs_alloc_stats;

/* The counters now. */
cs_alloc_stats cs_alloc_stats_get(void);

/* ---- Assertions ----------------------------------------------------------------------
 * CS_ASSERT(cond) guards against caller bugs (a NULL object, an index out of range): when
 * cond is false it prints "cshell: <file>:<line>: assertion failed: <cond>" to stderr and
 * aborts. It is active in every build (it does not depend on NDEBUG). Runtime and numerical
 * outcomes are statuses, never assertions. */
#define CS_ASSERT(cond) ((cond) ? (void)0 : cs_assert_fail(#cond, __FILE__, __LINE__))
/* Report a failed CS_ASSERT and abort. */
void cs_assert_fail(const char *cond, const char *file, int line) __attribute__((noreturn));

#ifdef __cplusplus
}
#endif
#endif
