/* Test helper shared by the design-family tests: a layout must become a design, a flat
 * linkage, and have zero elastic energy there. */
#ifndef CS_TEST_LAYOUT_CHECK_H
#define CS_TEST_LAYOUT_CHECK_H

#include "cshell/design_family.h"

/* Build design, flat linkage and energy of L (6 edges per segment), print one line with the
 * counts, fail unless the flat energy is below 1e-12; returns the linkage's joint count. */
int64_t cs_test_flat_linkage(const cs_layout *L, const char *label);

#endif
