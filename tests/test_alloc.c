/* The failure-injecting test allocator (see test_alloc.h). */
#include "test_alloc.h"

#include <execinfo.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/base.h"

static long alloc_calls, fail_at;
static bool alloc_failed, failed_shrink;

/* Count a call; true when it is the one to fail. */
static bool fails_now(bool shrink)
{
    ++alloc_calls;
    if (fail_at > 0 && alloc_calls == fail_at) {
        alloc_failed = true;
        failed_shrink = shrink;
        const char *trace = getenv("CS_TEST_ALLOC_BACKTRACE");
        if (trace && atol(trace) == fail_at) { /* where that failure lands (addresses for addr2line) */
            void *frames[32];
            backtrace_symbols_fd(frames, backtrace(frames, 32), 2);
        }
        return true;
    }
    return false;
}

static void *test_alloc(void *ctx, size_t size)
{
    (void)ctx;
    return fails_now(false) ? NULL : malloc(size);
}

static void *test_realloc(void *ctx, void *p, size_t size)
{
    (void)ctx;
    /* p is the raw block: its header holds the size asked of cs_malloc (cshell/base.h), and
     * size includes the header */
    size_t old;
    memcpy(&old, p, sizeof old);
    return fails_now(size - 16 <= old) ? NULL : realloc(p, size);
}

static void test_free(void *ctx, void *p)
{
    (void)ctx;
    free(p);
}

void test_alloc_install(void)
{
    static const cs_allocator a = {test_alloc, test_realloc, test_free, NULL};
    test_alloc_fail_at(0);
    cs_set_allocator(&a);
}

void test_alloc_uninstall(void) { cs_set_allocator(NULL); }

void test_alloc_fail_at(long n)
{
    fail_at = n > 0 ? n : 0;
    alloc_calls = 0;
    alloc_failed = failed_shrink = false;
}

long test_alloc_calls(void) { return alloc_calls; }

bool test_alloc_failed(void) { return alloc_failed; }

bool test_alloc_failed_shrink(void) { return failed_shrink; }
