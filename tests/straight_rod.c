/* A straight test rod (see straight_rod.h). */
#include "straight_rod.h"

#include "geom/vec3.h"
#include "test_util.h"

cs_rod *cs_test_straight_rod(int64_t ne, double L, cs_rod_edge_props props)
{
    double *pts = cs_malloc(sizeof(double) * 3 * (size_t)(ne + 1));
    cs_rod_edge_props *p = cs_malloc(sizeof *p * (size_t)ne);
    for (int64_t k = 0; k <= ne; ++k) v3_set(pts + 3 * k, L * (double)k / (double)ne, 0, 0);
    for (int64_t k = 0; k < ne; ++k) p[k] = props;
    cs_rod_def def = cs_rod_def_default();
    double d2[3] = {0, 0, 1};
    def.nv = ne + 1, def.rest_points = pts, def.props = p, def.rest_d2 = d2;
    cs_rod *rod = cs_rod_create(&def, NULL);
    assert_non_null(rod);
    cs_free(pts), cs_free(p);
    return rod;
}
