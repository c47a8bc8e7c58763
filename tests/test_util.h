/* Shared helpers for the tests: cmocka includes, a seeded random generator,
 * relative errors and finite-difference reporting. */
#ifndef CS_TEST_UTIL_H
#define CS_TEST_UTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

/* Small deterministic generator (xorshift64*), state owned by the test. */
typedef struct cs_test_rng {
    uint64_t s;
} cs_test_rng;

static inline double cs_test_uniform(cs_test_rng *r, double lo, double hi)
{
    r->s ^= r->s >> 12;
    r->s ^= r->s << 25;
    r->s ^= r->s >> 27;
    uint64_t v = r->s * 2685821657736338717ULL;
    return lo + (hi - lo) * ((double)(v >> 11) * (1.0 / 9007199254740992.0));
}

/* |a - b| / max(|b|, floor) over vectors, using Euclidean norms. */
static inline double cs_test_rel_err(const double *a, const double *b, size_t n, double floor_)
{
    double num = 0, den = 0;
    for (size_t i = 0; i < n; ++i) {
        num += (a[i] - b[i]) * (a[i] - b[i]);
        den += b[i] * b[i];
    }
    den = sqrt(den);
    return sqrt(num) / (den > floor_ ? den : floor_);
}

/* Print a measured relative error with its tolerance and fail the test if above. */
#define CS_CHECK_REL(label, err, tol)                                                      \
    do {                                                                                   \
        double cs_e_ = (err), cs_t_ = (tol);                                               \
        printf("    %-48s rel. error %.3e (tol %.1e)\n", (label), cs_e_, cs_t_);          \
        if (!(cs_e_ <= cs_t_)) fail_msg("%s: relative error %.3e > %.1e", (label), cs_e_, cs_t_); \
    } while (0)

#endif
