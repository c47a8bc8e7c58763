/* Strict reading of JSON input files (jansson) with JSON-path error messages.
 *
 * Design note: users edit these files by hand, so every problem is reported as one
 * line "<source>: <path>: <problem>" where path names the field the way one would
 * write it in code (rods[0].supports[1].vertex). The reader keeps the current path;
 * callers push a key or an index before looking inside and pop it afterwards. Key
 * getters look a key up in an object, check its type and finiteness, and leave the
 * output untouched when an optional key is absent (so the caller pre-sets defaults).
 * Unknown keys are errors, with a "did you mean" hint for near misses. Internal to
 * the io layer: jansson types never appear in the public headers. */
#ifndef CS_IO_JSON_READ_H
#define CS_IO_JSON_READ_H

#include <jansson.h>

#include "cshell/base.h"

#define CS_JR_PATH_LEN 256

/* Reader state: where errors go and the path of the value being read. */
typedef struct cs_jr {
    const char *source;        /* file name (or any label) that starts every message */
    char path[CS_JR_PATH_LEN]; /* current JSON path, "" at the top level */
    size_t len;                /* strlen(path) */
    cs_error *err;             /* may be NULL */
} cs_jr;

/* Start reading source at the top level. */
void cs_jr_init(cs_jr *r, const char *source, cs_error *err);
/* Parse text; a syntax error is reported with its line and column (CS_ERR_PARSE). */
json_t *cs_jr_parse(cs_jr *r, const char *text);
/* Append ".key" (or "key" at the top level) to the path; returns the mark for cs_jr_pop. */
size_t cs_jr_push_key(cs_jr *r, const char *key);
/* Append "[i]" to the path; returns the mark for cs_jr_pop. */
size_t cs_jr_push_index(cs_jr *r, size_t i);
/* Restore the path to a mark. */
void cs_jr_pop(cs_jr *r, size_t mark);
/* Report "<source>: <path>: <message>" with status st; returns st. */
cs_status cs_jr_fail(cs_jr *r, cs_status st, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Like cs_jr_fail for the field key of the current object. */
cs_status cs_jr_fail_key(cs_jr *r, const char *key, cs_status st, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Name of a JSON value's type for messages ("string", "array", ...). */
const char *cs_jr_type_name(const json_t *v);

/* Check that the current value is an object whose keys are all in allowed (NULL-terminated;
 * allowed NULL: any keys). */
cs_status cs_jr_check_object(cs_jr *r, const json_t *obj, const char *const *allowed);
/* The current value as a finite number. */
cs_status cs_jr_as_number(cs_jr *r, const json_t *v, double *out);
/* The current value as an array of exactly n finite numbers. */
cs_status cs_jr_as_vector(cs_jr *r, const json_t *v, int n, double *out);
/* The current value as an array of at least min_count points of dim numbers each, copied
 * into a new array (*out, dim * *count entries, free() it). */
cs_status cs_jr_as_points(cs_jr *r, const json_t *v, int dim, int64_t min_count, double **out,
                          int64_t *count);

/* Key getters: a missing key is an error only when required (else *out is untouched). */
cs_status cs_jr_object(cs_jr *r, const json_t *obj, const char *key, bool required,
                       const json_t **out);
cs_status cs_jr_array(cs_jr *r, const json_t *obj, const char *key, bool required,
                      const json_t **out);
cs_status cs_jr_string(cs_jr *r, const json_t *obj, const char *key, bool required,
                       const char **out);
cs_status cs_jr_number(cs_jr *r, const json_t *obj, const char *key, bool required, double *out);
/* An integer in [lo, hi]. */
cs_status cs_jr_integer(cs_jr *r, const json_t *obj, const char *key, bool required, int64_t lo,
                        int64_t hi, int64_t *out);
cs_status cs_jr_bool(cs_jr *r, const json_t *obj, const char *key, bool required, bool *out);
/* An array of exactly n finite numbers. */
cs_status cs_jr_vector(cs_jr *r, const json_t *obj, const char *key, bool required, int n,
                       double *out);
/* A number that must be > 0. */
cs_status cs_jr_positive(cs_jr *r, const json_t *obj, const char *key, bool required, double *out);

#endif
