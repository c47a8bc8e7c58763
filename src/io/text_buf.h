/* A growing text buffer for the hand-laid JSON writers (design_write.c, surface_format.c): printf
 * appends, JSON string literals and numbers that read back to the same double. After a failure
 * (out of memory) every append is a no-op and `failed` stays set. */
#ifndef CS_IO_TEXT_BUF_H
#define CS_IO_TEXT_BUF_H

#include <stdbool.h>
#include <stddef.h>

typedef struct csi_text_buf {
    char *s;   /* NUL-terminated text (cs_malloc'd), or NULL while empty */
    size_t n, cap;
    bool failed;
} csi_text_buf;

/* printf-style append. */
void csi_text_put(csi_text_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* A JSON string literal (quotes and backslashes escaped, control characters as \u00XX). */
void csi_text_string(csi_text_buf *b, const char *s);
/* A number that reads back to the same double: the shortest of %.15g, %.16g and %.17g that does
 * (%.17g always does), so that 0.1 stays 0.1; -0 as "-0.0" (JSON "-0" is the integer 0). */
void csi_text_exact(csi_text_buf *b, double v);

#endif
