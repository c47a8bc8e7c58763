/* The text buffer of the hand-laid JSON writers (text_buf.h). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "cshell/base.h"
#include "io/text_buf.h"

void csi_text_put(csi_text_buf *b, const char *fmt, ...)
{
    if (b->failed) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int m = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? b->cap - b->n : 0, fmt, ap);
        va_end(ap);
        if (m < 0) {
            b->failed = true;
            return;
        }
        if (b->s && b->n + (size_t)m < b->cap) {
            b->n += (size_t)m;
            return;
        }
        size_t cap = b->cap ? b->cap : 4096;
        while (cap <= b->n + (size_t)m) cap *= 2;
        char *s = cs_realloc(b->s, cap);
        if (!s) {
            b->failed = true;
            return;
        }
        b->s = s, b->cap = cap;
    }
}

void csi_text_string(csi_text_buf *b, const char *s)
{
    csi_text_put(b, "\"");
    for (const unsigned char *p = (const unsigned char *)s; *p; ++p) {
        if (*p == '"' || *p == '\\') csi_text_put(b, "\\%c", *p);
        else if (*p < 0x20) csi_text_put(b, "\\u%04x", *p);
        else csi_text_put(b, "%c", *p);
    }
    csi_text_put(b, "\"");
}

void csi_text_exact(csi_text_buf *b, double v)
{
    if (v == 0 && signbit(v)) {
        csi_text_put(b, "-0.0");
        return;
    }
    char s[32];
    for (int p = 15; p <= 17; ++p) {
        snprintf(s, sizeof s, "%.*g", p, v);
        if (p == 17 || strtod(s, NULL) == v) break;
    }
    csi_text_put(b, "%s", s);
}
