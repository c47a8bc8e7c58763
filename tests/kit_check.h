/* Checks shared by the kit's test suites (test_kit.c, test_kit_ortho.c). */
#ifndef CS_TEST_KIT_CHECK_H
#define CS_TEST_KIT_CHECK_H

#include <stdint.h>

#include "cshell/kit.h"

/* The rest map's VJP (cs_kit_rational_rest_vjp) at r's initial q̃ against central differences of
 * cs_kit_rational_rest_params (h = 1e-6) for random w and a random direction from seed: the
 * relative error of the directional derivative. */
double cs_test_kit_rest_vjp_error(const cs_kit_rational *r, uint64_t seed);

#endif
