/* Shared checks of the fuzz harnesses (see fuzz/fuzz.h). */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz.h"

char *csi_fuzz_text(const uint8_t *data, size_t size)
{
    char *t = cs_malloc(size + 1);
    if (!t) abort();
    if (size) memcpy(t, data, size);
    t[size] = '\0';
    return t;
}

void csi_fuzz_check(const char *reader, cs_status st, const cs_error *err)
{
    if (st == CS_OK) return;
    /* an error must be a fatal status with its one-line message */
    bool ok = st < 0 && err->status == st && err->message[0] != '\0';
    for (const char *c = err->message; ok && *c; ++c) ok = (unsigned char)*c >= 0x20 && *c != 0x7f;
    if (ok) return;
    fprintf(stderr, "fuzz %s: status %d (%s), reported %d: '%s'\n", reader, (int)st, cs_status_name(st),
            (int)err->status, err->message);
    abort();
}
