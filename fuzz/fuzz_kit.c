/* Fuzz harness of the cshell.kit/1 reader (see fuzz/fuzz.h): a kit that is read becomes the fixed
 * parts of a projection (cs_kit_project_create) of one element of every kind it has parts for; the
 * realized elements must then be exactly parts of the kit, its values unchanged. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/kit_format.h"
#include "fuzz.h"

static void project(const cs_kit_file *f)
{
    cs_kit_element el[CS_KIT_NKINDS];
    double q[4], out[4];
    int64_t n = 0, nv = 0, nparts[CS_KIT_NKINDS];
    static const double start[CS_KIT_NKINDS][2] = {{0.3, 0.2}, {0.25, 0}, {-0.5, 0}};
    for (int k = 0; k < CS_KIT_NKINDS; ++k) {
        nparts[k] = cs_kit_file_nparts(f, (cs_kit_kind)k);
        if (nparts[k] == 0) continue;
        el[n++] = (cs_kit_element){(cs_kit_kind)k, nv, 0, k == CS_KIT_ANGULAR ? -1 : 0, k == CS_KIT_ANGULAR ? 0 : -1};
        for (int a = 0; a < cs_kit_kind_size((cs_kit_kind)k); ++a) q[nv++] = start[k][a];
    }
    cs_error err;
    cs_kit_projection *pr = cs_kit_project_create(nv, n, el, nparts, cs_kit_file_values(f), cs_kit_file_length_scale(f),
                                                  1, q, &err);
    csi_fuzz_check("kit projection", pr ? CS_OK : err.status, &err);
    if (!pr) return;
    cs_kit_projection_apply(pr, q, out);
    const int64_t *c = cs_kit_projection_assignment(pr);
    const bool *m = cs_kit_projection_mirrored(pr);
    for (int64_t i = 0; i < n; ++i) {
        const double *p = cs_kit_file_parts(f, el[i].kind) + cs_kit_kind_size(el[i].kind) * c[i];
        const double *o = out + el[i].var;
        bool same = el[i].kind == CS_KIT_ANGULAR ? o[0] == (m[i] ? -p[0] : p[0])
                  : el[i].kind == CS_KIT_END       ? o[0] == p[0]
                                                   : o[m[i]] == p[0] && o[1 - m[i]] == p[1];
        if (!same) {
            fprintf(stderr, "fuzz kit: element %lld is not its part %lld\n", (long long)i, (long long)c[i]);
            abort();
        }
    }
    int64_t nval = cs_kit_projection_nvalues(pr);
    double *v = cs_malloc(sizeof(double) * (size_t)(nval + 1));
    if (!v) abort();
    cs_kit_projection_values(pr, v);
    if (nval != cs_kit_file_nvalues(f) || memcmp(v, cs_kit_file_values(f), sizeof(double) * (size_t)nval) != 0) {
        fprintf(stderr, "fuzz kit: the projection changed the kit's values\n");
        abort();
    }
    cs_free(v);
    cs_kit_projection_destroy(&pr);
}

int csi_fuzz_kit(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_kit_file *f = cs_kit_file_parse(text, "fuzz.json", &err);
    csi_fuzz_check("kit", f ? CS_OK : err.status, &err);
    if (f) project(f);
    cs_kit_file_destroy(&f);
    cs_free(text);
    return 0;
}
