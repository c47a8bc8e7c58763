/* Pieces of kit.json shared by the C-shell and the orthogonal-grid kits (kit_json.h). */
#include "kit_json.h"

static const char *const kind_names[] = {"linear", "end", "angular"};

void cs_cli_kit_json_file(cs_atomic_file *f, cs_error *err, const char *path)
{
    cs_atomic_printf(f, err, "      \"file\": \"");
    for (const char *s = path; *s; ++s)
        cs_atomic_printf(f, err, *s == '"' || *s == '\\' ? "\\%c" : (unsigned char)*s < 32 ? "?" : "%c", *s);
    cs_atomic_printf(f, err, "\",\n");
}

void cs_cli_kit_json_parts(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, double P,
                           const cs_kit_element *el, int64_t nel, const int *nparts)
{
    const int64_t *c = cs_kit_projection_assignment(pr);
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.kit/1\",\n");
    cs_atomic_printf(f, err, "  \"length_scale\": %.17g,\n  \"projection_energy\": %.17g,\n",
                     cs_kit_projection_length_scale(pr), P);
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) {
        int d = cs_kit_kind_size((cs_kit_kind)kind);
        double unit = kind == CS_KIT_ANGULAR ? 180 / CS_PI : 1;
        const double *p = cs_kit_projection_parts(pr, (cs_kit_kind)kind);
        cs_atomic_printf(f, err, "  \"%s_parts%s\": [", kind_names[kind], kind == CS_KIT_ANGULAR ? "_deg" : "");
        for (int i = 0; i < nparts[kind]; ++i) {
            int64_t count = 0;
            for (int64_t j = 0; j < nel; ++j) count += el[j].kind == (cs_kit_kind)kind && c[j] == i;
            cs_atomic_printf(f, err, "%s{\"count\": %lld, \"values\": [", i ? ", " : "", (long long)count);
            for (int a = 0; a < d; ++a) cs_atomic_printf(f, err, "%s%.17g", a ? ", " : "", unit * p[d * i + a]);
            cs_atomic_printf(f, err, "]}");
        }
        cs_atomic_printf(f, err, "],\n");
    }
}

void cs_cli_kit_json_elements(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_element *el,
                              int64_t el0, int64_t n)
{
    const int64_t *c = cs_kit_projection_assignment(pr);
    const bool *m = cs_kit_projection_mirrored(pr);
    cs_atomic_printf(f, err, "      \"elements\": [\n");
    for (int64_t j = 0; j < n; ++j) {
        const cs_kit_element *e = &el[el0 + j];
        cs_atomic_printf(f, err, "        {\"kind\": \"%s\", \"rod\": %lld, \"%s\": %lld, \"part\": %lld, "
                                 "\"mirrored\": %s}%s\n", kind_names[e->kind], (long long)e->rod,
                         e->kind == CS_KIT_ANGULAR ? "segment" : "joint",
                         (long long)(e->kind == CS_KIT_ANGULAR ? e->segment : e->joint), (long long)c[el0 + j],
                         m[el0 + j] ? "true" : "false", j + 1 < n ? "," : "");
    }
    cs_atomic_printf(f, err, "      ]\n");
}
