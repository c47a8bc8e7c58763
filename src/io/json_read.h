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
typedef struct csi_json_reader {
    const char *source;        /* file name (or any label) that starts every message */
    char path[CS_JR_PATH_LEN]; /* current JSON path, "" at the top level */
    size_t len;                /* strlen(path) */
    cs_error *err;             /* may be NULL */
} csi_json_reader;

/* Route jansson's allocation through cs_malloc and cs_free (once per process; every io entry
 * that makes jansson values calls it first, so that all of them come from the library's
 * allocator and text from json_dumps is released with cs_free). */
void csi_json_use_allocator(void);
/* The text of root (json_dumps with flags; root released), or NULL with CS_ERR_NOMEM "<what>: out
 * of memory" when dumping fails or when any allocation failed since the count failures
 * (cs_alloc_stats_get().failures taken before building root): jansson's setters and appenders
 * drop a value they cannot store (json_object_set_new(o, k, NULL)), so a tree built by nested
 * calls is checked as a whole. */
char *csi_json_dump(json_t *root, size_t flags, uint64_t failures, const char *what, cs_error *err);
/* Start reading source at the top level. */
void csi_json_init(csi_json_reader *r, const char *source, cs_error *err);
/* Parse text; a syntax error is reported with its line and column (CS_ERR_PARSE). */
json_t *csi_json_parse(csi_json_reader *r, const char *text);
/* A reader of a whole document: the object it makes from root (NULL with r's error set). */
typedef void *(*csi_json_doc_fn)(csi_json_reader *r, const json_t *root);
/* read's object from text (source names it in messages, fallback when NULL): CS_ERR_INVALID for a
 * NULL text, the parse error, or read's; the parsed tree is released after. */
void *csi_json_read_text(const char *text, const char *source, const char *fallback, csi_json_doc_fn read,
                         cs_error *err);
/* The same from the file path (its name the source; what names the reader when path is NULL). */
void *csi_json_read_path(const char *path, const char *what, csi_json_doc_fn read, cs_error *err);
/* Append ".key" (or "key" at the top level) to the path; returns the mark for csi_json_pop. */
size_t csi_json_push_key(csi_json_reader *r, const char *key);
/* Append "[i]" to the path; returns the mark for csi_json_pop. */
size_t csi_json_push_index(csi_json_reader *r, size_t i);
/* Restore the path to a mark. */
void csi_json_pop(csi_json_reader *r, size_t mark);
/* Reader of entry k of an array (v its value) for csi_json_each. */
typedef cs_status (*csi_json_item_fn)(csi_json_reader *r, const json_t *v, int64_t k, void *ctx);
/* item on every entry of the array arr (found under key of the current object, which the path
 * names), in order, with the path at key[k]; stops at the first status other than CS_OK. */
cs_status csi_json_each(csi_json_reader *r, const json_t *arr, const char *key, csi_json_item_fn item, void *ctx);
/* Report "<source>: <path>: <message>" with status st; returns st. */
cs_status csi_json_fail(csi_json_reader *r, cs_status st, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Like csi_json_fail for the field key of the current object. */
cs_status csi_json_fail_key(csi_json_reader *r, const char *key, cs_status st, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* Name of a JSON value's type for messages ("string", "array", ...). */
const char *csi_json_type_name(const json_t *v);

/* Check that the current value is an object whose keys are all in allowed (NULL-terminated;
 * allowed NULL: any keys). */
cs_status csi_json_check_object(csi_json_reader *r, const json_t *obj, const char *const *allowed);
/* The current value as a finite number. */
cs_status csi_json_as_number(csi_json_reader *r, const json_t *v, double *out);
/* The current value as an array of exactly n finite numbers. */
cs_status csi_json_as_vector(csi_json_reader *r, const json_t *v, int n, double *out);
/* The current value as an array of at least min_count points of dim numbers each, copied
 * into a new array (*out, dim * *count entries, cs_free() it). */
cs_status csi_json_as_points(csi_json_reader *r, const json_t *v, int dim, int64_t min_count, double **out,
                          int64_t *count);

/* Key getters: a missing key is an error only when required (else *out is untouched). */
cs_status csi_json_object(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                       const json_t **out);
cs_status csi_json_array(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                      const json_t **out);
cs_status csi_json_string(csi_json_reader *r, const json_t *obj, const char *key, bool required,
                       const char **out);
cs_status csi_json_number(csi_json_reader *r, const json_t *obj, const char *key, bool required, double *out);
/* An integer in [lo, hi]. */
cs_status csi_json_integer(csi_json_reader *r, const json_t *obj, const char *key, bool required, int64_t lo,
                        int64_t hi, int64_t *out);
/* A required index (an integer >= 0; its upper bound is the caller's to check). */
cs_status csi_json_index(csi_json_reader *r, const json_t *obj, const char *key, int64_t *out);
cs_status csi_json_bool(csi_json_reader *r, const json_t *obj, const char *key, bool required, bool *out);
/* An array of exactly n finite numbers. */
cs_status csi_json_vector(csi_json_reader *r, const json_t *obj, const char *key, bool required, int n,
                       double *out);
/* A number that must be > 0. */
cs_status csi_json_positive(csi_json_reader *r, const json_t *obj, const char *key, bool required, double *out);

#endif
