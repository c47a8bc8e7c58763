/* Shared check of layouts: design -> flat linkage -> zero energy (see layout_check.h). */
#include "layout_check.h"

#include <stdlib.h>

#include "cshell/design.h"
#include "cshell/linkage.h"
#include "test_util.h"

int64_t cs_test_flat_linkage(const cs_layout *L, const char *label)
{
    cs_design_def dd = cs_layout_design_def(L, NULL);
    dd.edges_per_segment = 6;
    cs_error err;
    cs_design *d = cs_design_create(&dd, &err);
    if (!d) fail_msg("%s: cs_design_create: %s", label, err.message);
    double *q = cs_malloc(sizeof(double) * (size_t)cs_design_nvars(d));
    cs_layout_q(L, q);
    cs_rod_edge_props pr = {1.0, {0.02, 0.0, 0.05}, 0.03, 1.0};
    cs_design_linkage dl;
    if (cs_design_to_linkage_def(d, q, &pr, &dl, &err) != CS_OK) fail_msg("%s: to_linkage_def: %s", label, err.message);
    cs_linkage *lk = cs_linkage_create(&dl.def, &err);
    if (!lk) fail_msg("%s: cs_linkage_create: %s", label, err.message);
    double e = cs_linkage_energy(lk, cs_linkage_state(lk), NULL);
    int64_t nj = cs_linkage_njoints(lk);
    printf("    %-30s nodes %4lld curves %3lld segments %4lld joints %4lld, flat energy %.2e\n", label,
           (long long)L->nnodes, (long long)L->ncurves, (long long)cs_layout_nsegments(L), (long long)nj, e);
    assert_true(e < 1e-12);
    cs_linkage_destroy(&lk);
    cs_design_linkage_free(&dl);
    cs_design_destroy(&d);
    cs_free(q);
    return nj;
}
