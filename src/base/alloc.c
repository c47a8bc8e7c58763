/* The library's allocator: a replaceable backend, a size header in front of every block and
 * atomic counters (see include/cshell/base.h). */
#include "cshell/base.h"

#include <stdatomic.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Bytes in front of each block: its size, padded to keep the block 16-byte aligned. */
#define HEADER 16
_Static_assert(HEADER >= sizeof(size_t), "the header holds the block size");

static void *default_alloc(void *ctx, size_t size)
{
    (void)ctx;
    return malloc(size);
}

static void *default_realloc(void *ctx, void *p, size_t size)
{
    (void)ctx;
    return realloc(p, size);
}

static void default_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

static const cs_allocator default_allocator = {default_alloc, default_realloc, default_free, NULL};
static cs_allocator current = {default_alloc, default_realloc, default_free, NULL};

static atomic_size_t live_bytes, peak_bytes;
static atomic_ullong live_blocks, calls, failures;

void cs_set_allocator(const cs_allocator *a) { current = a ? *a : default_allocator; }

cs_alloc_stats cs_alloc_stats_get(void)
{
    cs_alloc_stats s;
    s.bytes = atomic_load(&live_bytes);
    s.peak_bytes = atomic_load(&peak_bytes);
    s.blocks = atomic_load(&live_blocks);
    s.calls = atomic_load(&calls);
    s.failures = atomic_load(&failures);
    return s;
}

/* Live bytes change from old to size; the peak follows. */
static void count_bytes(size_t size, size_t old)
{
    if (size < old) {
        atomic_fetch_sub(&live_bytes, old - size);
        return;
    }
    size_t now = atomic_fetch_add(&live_bytes, size - old) + (size - old);
    size_t peak = atomic_load(&peak_bytes);
    while (now > peak && !atomic_compare_exchange_weak(&peak_bytes, &peak, now)) {
    }
}

/* The user pointer of a new raw block of size bytes (its header filled, counted). */
static void *finish(unsigned char *raw, size_t size)
{
    if (!raw) {
        atomic_fetch_add(&failures, 1);
        return NULL;
    }
    memcpy(raw, &size, sizeof size);
    atomic_fetch_add(&live_blocks, 1);
    count_bytes(size, 0);
    return raw + HEADER;
}

void *cs_malloc(size_t size)
{
    atomic_fetch_add(&calls, 1);
    if (size > SIZE_MAX - HEADER) return finish(NULL, 0);
    return finish(current.alloc(current.ctx, size + HEADER), size);
}

void *cs_calloc(size_t n, size_t size)
{
    atomic_fetch_add(&calls, 1);
    if (size && n > (SIZE_MAX - HEADER) / size) return finish(NULL, 0);
    size_t bytes = n * size;
    unsigned char *raw;
    if (current.alloc == default_alloc) {
        raw = calloc(1, bytes + HEADER); /* zeroed pages come cheaply from the system */
    } else {
        raw = current.alloc(current.ctx, bytes + HEADER);
        if (raw) memset(raw + HEADER, 0, bytes);
    }
    return finish(raw, bytes);
}

void *cs_realloc(void *p, size_t size)
{
    if (!p) return cs_malloc(size);
    atomic_fetch_add(&calls, 1);
    unsigned char *old = (unsigned char *)p - HEADER;
    size_t old_size;
    memcpy(&old_size, old, sizeof old_size);
    unsigned char *raw = NULL;
    if (size <= SIZE_MAX - HEADER) {
        if (current.realloc) {
            raw = current.realloc(current.ctx, old, size + HEADER);
        } else if ((raw = current.alloc(current.ctx, size + HEADER))) {
            memcpy(raw + HEADER, p, old_size < size ? old_size : size);
            current.free(current.ctx, old);
        }
    }
    if (!raw) {
        atomic_fetch_add(&failures, 1);
        return NULL;
    }
    memcpy(raw, &size, sizeof size);
    count_bytes(size, old_size);
    return raw + HEADER;
}

void cs_free(void *p)
{
    if (!p) return;
    unsigned char *raw = (unsigned char *)p - HEADER;
    size_t size;
    memcpy(&size, raw, sizeof size);
    atomic_fetch_sub(&live_blocks, 1);
    atomic_fetch_sub(&live_bytes, size);
    current.free(current.ctx, raw);
}

char *cs_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = cs_malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}
