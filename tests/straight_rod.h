/* Test fixture shared by the rod validation and eigen-solver tests: a straight rod along +x. */
#ifndef CS_TEST_STRAIGHT_ROD_H
#define CS_TEST_STRAIGHT_ROD_H

#include "cshell/rod.h"

/* A straight rod of ne edges from the origin along +x, length L, every edge with props, d2 along
 * +z; fails the test when it cannot be built. */
cs_rod *cs_test_straight_rod(int64_t ne, double L, cs_rod_edge_props props);

#endif
