/* A test allocator for failure injection: counts the library's allocation calls and makes the
 * n-th one fail.
 *
 * Use: test_alloc_install(); test_alloc_fail_at(n); call the library (its n-th allocation from
 * now returns NULL, and every later one succeeds); read test_alloc_calls() and
 * test_alloc_failed(); test_alloc_uninstall(). With CS_TEST_ALLOC_BACKTRACE=n in the environment,
 * the stack of the n-th call is printed to stderr when it fails (addresses for addr2line). Blocks are plain malloc blocks, so blocks made
 * before installing may be freed while it is installed and the other way round. */
#ifndef CS_TEST_ALLOC_H
#define CS_TEST_ALLOC_H

#include <stdbool.h>

/* Put the counting allocator in place (cs_set_allocator), disarmed, counter at 0. */
void test_alloc_install(void);
/* Restore the default allocator (cs_set_allocator(NULL)). */
void test_alloc_uninstall(void);
/* Arm: the n-th allocation call from now (1 = the next) fails; n <= 0 disarms. Resets the
 * counter and the failed flag. */
void test_alloc_fail_at(long n);
/* Allocation calls (alloc and realloc) since installing or arming. */
long test_alloc_calls(void);
/* True once the armed failure has happened. */
bool test_alloc_failed(void);
/* True when the failed call was a cs_realloc that shrinks its block (which a caller may absorb,
 * keeping the larger block). */
bool test_alloc_failed_shrink(void);

#endif
