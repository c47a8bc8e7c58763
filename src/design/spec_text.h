/* cshell — internals of the text forms of edits and family options (design_edit.h,
 * design_family_def.h): the key=value items of a spec, key lists for messages, and a growing
 * text buffer with numbers in their shortest exact form. */
#ifndef CS_DESIGN_SPEC_TEXT_H
#define CS_DESIGN_SPEC_TEXT_H

#include <stdbool.h>
#include <stddef.h>

#include "cshell/base.h"

/* How the items of a spec are split (KIND:key=value,key=value,...). */
typedef enum csi_spec_syntax {
    CSI_SPEC_LISTS = 0, /* edits: a piece without '=' continues the previous value (lists), an
                           empty value is an error of its own */
    CSI_SPEC_SINGLE = 1 /* polar edits: every comma ends an item */
} csi_spec_syntax;

/* Called for each item with the index of its key in the kind's key list and its value
 * (terminated); a status with err set, or CS_OK. */
typedef cs_status (*csi_spec_item_fn)(void *ctx, int key, const char *value, cs_error *err);

/* The kind of spec among names (nnames): its index, or -1 after "unknown edit '...' (edits:
 * ...)"; *body gets the text after ':' (NULL when there is none). */
int csi_spec_kind(const char *spec, const char *const *names, int nnames, const char **body, cs_error *err);
/* Split body into key=value items and call fn for each: unknown keys (keys: NULL-terminated,
 * kind names the kind in messages), keys given twice and pieces that are not key=value are
 * errors. seen (one entry per key, cleared by the caller) marks the keys found. */
cs_status csi_spec_items(const char *body, csi_spec_syntax syntax, const char *kind, const char *const *keys,
                         bool *seen, csi_spec_item_fn fn, void *ctx, cs_error *err);
/* "a, b, c": the keys (NULL-terminated) into buf. */
void csi_spec_key_list(const char *const *keys, char *buf, size_t size);

/* A growing text (cs_malloc); failed is set when an allocation failed. */
typedef struct csi_text {
    char *s;
    size_t len, cap;
    bool failed;
} csi_text;
/* Append printf-style. */
void csi_text_add(csi_text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Append v in the shortest of %.15g, %.16g, %.17g that reads back as v (so that a formatted
 * spec reads back exactly, yet 0.1 stays "0.1"). */
void csi_text_number(csi_text *t, double v);

#endif
