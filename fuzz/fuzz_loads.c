/* Fuzz harness of the cshell.loads/1 reader (see fuzz/fuzz.h): a file that is read is checked
 * against a small fixed linkage (two crossing rods, one joint, average-angle variables); when its
 * indices fit, its supports give a mask and its loads are set, and the loaded energy and gradient
 * at the rest state are evaluated (a refusal comes with a message). */
#include <stdlib.h>
#include <string.h>

#include "cshell/loads_format.h"
#include "fuzz.h"

static cs_linkage *cross(void)
{
    double p0[3] = {0, 0, 0};
    const double ends[4][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}};
    cs_linkage_segment_def s[4];
    for (int k = 0; k < 4; ++k) {
        s[k] = cs_linkage_segment_def_default();
        s[k].props = (cs_rod_edge_props){1e3, {1, 0, 1}, 0.8, 0.1};
        s[k].rod = k / 2;
        s[k].joint_start = k % 2 ? 0 : -1, s[k].joint_end = k % 2 ? -1 : 0;
        memcpy(k % 2 ? s[k].free_end : s[k].free_start, ends[k], sizeof ends[k]);
    }
    cs_linkage_def def = cs_linkage_def_default();
    def.njoints = 1, def.joint_positions = p0, def.nsegments = 4, def.segments = s;
    def.edges_per_segment = 5, def.average_angle = true;
    return cs_linkage_create(&def, NULL);
}

int csi_fuzz_loads(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_loads_file *f = cs_loads_file_parse(text, "fuzz.json", &err);
    csi_fuzz_check("loads", f ? CS_OK : err.status, &err);
    cs_linkage *lk = f ? cross() : NULL;
    if (lk && cs_loads_file_check(f, lk, &err) == CS_OK) {
        int64_t n = cs_linkage_nvars(lk), ns = 0;
        const cs_linkage_support *sup = cs_loads_file_supports(f, &ns);
        bool *fixed = cs_malloc(sizeof(bool) * (size_t)n);
        double *g = cs_malloc(sizeof(double) * (size_t)n);
        cs_status st = fixed && g ? cs_linkage_support_mask(lk, ns, sup, cs_loads_file_hold(f), fixed, &err) : CS_ERR_NOMEM;
        if (st == CS_OK) st = cs_linkage_set_loads(lk, cs_loads_file_loads(f), &err);
        if (st == CS_OK) {
            const double *q = cs_linkage_state(lk);
            (void)cs_linkage_energy(lk, q, NULL); /* finite inputs may overflow (1e308 N): no promise */
            st = cs_linkage_gradient(lk, q, g, &err);
            if (st != CS_OK) csi_fuzz_check("loaded gradient", st, &err);
        } else if (st != CS_ERR_NOMEM) {
            csi_fuzz_check("loads on the linkage", st, &err);
        }
        cs_free(fixed), cs_free(g);
    } else if (lk) {
        csi_fuzz_check("loads check", err.status, &err);
    }
    cs_linkage_destroy(&lk);
    cs_loads_file_destroy(&f);
    cs_free(text);
    return 0;
}
