/* One test binary for the whole library: each module contributes a suite
 * (tests/test_<module>.c defining test_<module>_run). Usage:
 *   cshell_tests [NAME_PATTERN]   run only tests whose name matches (cmocka glob) */
#include <stdio.h>

#include "test_util.h"

/* Suites are weak so that the binary links while a module's tests are absent. */
#define CS_SUITE(name) int test_##name##_run(void) __attribute__((weak));
#include "suites.def"
#undef CS_SUITE

int main(int argc, char **argv)
{
    if (argc > 1) cmocka_set_test_filter(argv[1]);
    int failed = 0, suites = 0;
#define CS_SUITE(name)                                \
    if (test_##name##_run) {                          \
        failed += test_##name##_run();                \
        ++suites;                                     \
    }
#include "suites.def"
#undef CS_SUITE
    printf("cshell_tests: %d suites, %d failed tests\n", suites, failed);
    return failed ? 1 : 0;
}
