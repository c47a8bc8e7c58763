/* cshell — base types shared by every module: status codes and error reports, constants,
 * a monotonic clock.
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
/* Record status and a printf-style message (no-op when err is NULL); returns status. */
cs_status cs_error_set(cs_error *err, cs_status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Short lowercase name of a status ("ok", "not_converged", "invalid", ...). */
const char *cs_status_name(cs_status status);
/* True when every entry of v[0..n) is finite. */
bool cs_all_finite(const double *v, size_t n);

/* Library version string, e.g. "0.1.0". */
const char *cs_version(void);

/* π, and one degree in radians (angles in files and options are in degrees). */
#define CS_PI 3.14159265358979323846
#define CS_DEG (CS_PI / 180.0)

/* Seconds on a monotonic clock (CLOCK_MONOTONIC) since an arbitrary origin: for timings. */
double cs_clock_seconds(void);

#ifdef __cplusplus
}
#endif
#endif
