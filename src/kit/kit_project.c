/* Projection of new designs onto an existing kit (thesis §5.8, Fig. 5.13; cshell/kit.h design note,
 * docs/kit.md "Projection onto an existing kit"): the kit's parts fixed, stage 1 over the designs'
 * elements against them, then every element snapped onto its nearest part. */
#include "cshell/kit.h"

#include <string.h>

cs_kit_projection *cs_kit_project_create(int64_t nvars, int64_t nelements, const cs_kit_element *elements,
                                         const int64_t nparts[CS_KIT_NKINDS], const double *values,
                                         double length_scale, double weight, const double *qt, cs_error *err)
{
    CS_ASSERT(nparts && values && qt);
    cs_kit_projection_def def = cs_kit_projection_def_default();
    for (int k = 0; k < CS_KIT_NKINDS; ++k) def.nparts[k] = nparts[k];
    def.length_scale = length_scale, def.weight = weight, def.fixed_parts = true;
    cs_kit_projection *pr = cs_kit_projection_create(nvars, nelements, elements, &def, err);
    if (!pr) return NULL;
    double P;
    cs_status st = cs_kit_projection_set_values(pr, values, err);
    /* one assignment round: with the parts fixed it cannot change again */
    if (st == CS_OK) st = cs_kit_projection_solve(pr, qt, &P, err);
    if (st != CS_OK) cs_kit_projection_destroy(&pr);
    return pr;
}

cs_status cs_kit_project(cs_kit_opt *o, cs_kit_projection *pr, double *qt, double *qk, int64_t max_iterations,
                         cs_opt_report *rep, cs_error *err)
{
    CS_ASSERT(o && pr && qt && qk && max_iterations >= 0);
    if (!cs_kit_projection_fixed_parts(pr))
        return cs_error_set(err, CS_ERR_INVALID, "kit projection onto a kit: the parts are not fixed");
    cs_status st = CS_OK;
    if (rep) memset(rep, 0, sizeof *rep);
    if (max_iterations > 0) st = cs_kit_opt_stage1(o, qt, max_iterations, rep, err);
    else {
        double P;
        st = cs_kit_projection_refine(pr, qt, &P, NULL, err);
    }
    if (st >= CS_OK) cs_kit_projection_apply(pr, qt, qk);
    return st;
}
