/* What the C-shell and the orthogonal-grid kits share (kit_common.h). */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "kit_common.h"

static const char *const kind_names[] = {"linear", "end", "angular"};

void cs_cli_kit_json_path(cs_atomic_file *f, cs_error *err, const char *indent, const char *key, const char *path)
{
    cs_atomic_printf(f, err, "%s\"%s\": \"", indent, key);
    for (const char *s = path; *s; ++s)
        cs_atomic_printf(f, err, *s == '"' || *s == '\\' ? "\\%c" : (unsigned char)*s < 32 ? "?" : "%c", *s);
    cs_atomic_printf(f, err, "\",\n");
}

void cs_cli_kit_json_file(cs_atomic_file *f, cs_error *err, const char *path)
{
    cs_cli_kit_json_path(f, err, "      ", "file", path);
}

static void json_parts(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_file *kit,
                       double P, const cs_kit_element *el, int64_t nel, const int *nparts)
{
    const int64_t *c = cs_kit_projection_assignment(pr);
    cs_atomic_printf(f, err, "{\n  \"format\": \"cshell.kit/1\",\n");
    cs_atomic_printf(f, err, "  \"length_scale\": %.17g,\n  \"projection_energy\": %.17g,\n",
                     cs_kit_projection_length_scale(pr), P);
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) {
        int d = cs_kit_kind_size((cs_kit_kind)kind);
        /* an existing kit's numbers as its file gives them (degrees not converted twice) */
        double unit = kind == CS_KIT_ANGULAR && !kit ? 180 / CS_PI : 1;
        const double *p = kit ? cs_kit_file_written(kit, (cs_kit_kind)kind) : cs_kit_projection_parts(pr, (cs_kit_kind)kind);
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

static void json_elements(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_element *el,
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

/* "reuse" (thesis Fig. 5.15): the pieces to make, the pairwise Jaccard indices of the designs' sets
 * of linear and end parts with their mean, and per subset size k >= 2 the mean index over all
 * subsets of k designs (cs_kit_reuse_compute; null beyond CS_KIT_REUSE_SUBSET_DESIGNS designs). */
static void json_reuse(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_element *el,
                       int64_t nel, int ndesigns, const int64_t *el0, const int64_t *n)
{
    cs_kit_reuse r;
    if (cs_kit_reuse_compute(pr, el, nel, ndesigns, el0, n, &r, err) != CS_OK) return;
    cs_atomic_printf(f, err, "  \"reuse\": {\"pieces\": %lld, \"pairwise_jaccard\": [", (long long)r.pieces);
    for (int i = 0; i < ndesigns; ++i) {
        cs_atomic_printf(f, err, "%s[", i ? ", " : "");
        for (int j = 0; j < ndesigns; ++j)
            cs_atomic_printf(f, err, "%s%.17g", j ? ", " : "", r.pairwise[(size_t)i * (size_t)ndesigns + (size_t)j]);
        cs_atomic_printf(f, err, "]");
    }
    cs_atomic_printf(f, err, "], \"mean_jaccard\": %.17g, \"subset_jaccard\": ", r.mean);
    if (ndesigns > CS_KIT_REUSE_SUBSET_DESIGNS) {
        cs_atomic_printf(f, err, "null},\n");
    } else {
        cs_atomic_printf(f, err, "[");
        for (int s = 0; s < r.nsubsets; ++s)
            cs_atomic_printf(f, err, "%s{\"designs\": %d, \"mean\": %.17g}", s ? ", " : "", s + 2, r.subset_mean[s]);
        cs_atomic_printf(f, err, "]},\n");
    }
    cs_kit_reuse_free(&r);
}

void cs_cli_kit_json(cs_atomic_file *f, cs_error *err, const cs_kit_projection *pr, const cs_kit_file *kit, double P,
                     const cs_kit_element *el,
                     int64_t nel, const int *nparts, int ndesigns, const char *const *files, const int64_t *el0,
                     const int64_t *n, cs_cli_kit_fields_fn fields, void *ctx)
{
    json_parts(f, err, pr, kit, P, el, nel, nparts);
    json_reuse(f, err, pr, el, nel, ndesigns, el0, n);
    cs_atomic_printf(f, err, "  \"designs\": [\n");
    for (int i = 0; i < ndesigns; ++i) {
        cs_atomic_printf(f, err, "    {\n");
        cs_cli_kit_json_file(f, err, files[i]);
        fields(ctx, i, f, err);
        json_elements(f, err, pr, el, el0[i], n[i]);
        cs_atomic_printf(f, err, "    }%s\n", i + 1 < ndesigns ? "," : "");
    }
    cs_atomic_printf(f, err, "  ]\n}\n");
}

void cs_cli_kit_concat(int ndesigns, cs_kit_rational *const *r, const int64_t *var0, const int64_t *el0, double *qt,
                       cs_kit_element *el)
{
    for (int i = 0; i < ndesigns; ++i) {
        memcpy(qt + var0[i], cs_kit_rational_q0(r[i]), sizeof(double) * (size_t)cs_kit_rational_nvars(r[i]));
        const cs_kit_element *e = cs_kit_rational_elements(r[i]);
        for (int64_t j = 0; j < cs_kit_rational_nelements(r[i]); ++j) {
            el[el0[i] + j] = e[j];
            el[el0[i] + j].var += var0[i];
        }
    }
}

cs_atomic_dir *cs_cli_kit_outputs(const char *dir, int ndesigns, const char *extra0, const char *extra1,
                                  const char *const *more, cs_cli_kit_names *names,
                                  void (*json)(const void *ctx, cs_atomic_file *f, cs_error *err), const void *ctx,
                                  cs_error *err)
{
    CS_ASSERT(ndesigns >= 0 && ndesigns <= CS_CLI_KIT_MAX_DESIGNS);
    const char **nm = names->names;
    nm[0] = "kit.json";
    for (int i = 0; i < ndesigns; ++i)
        snprintf(names->pictures[i], sizeof names->pictures[i], "design%d.png", i + 1), nm[i + 1] = names->pictures[i];
    int n = ndesigns + 1;
    if (extra0) nm[n++] = extra0;
    if (extra1) nm[n++] = extra1;
    names->more = n;
    for (int k = 0; more && more[k]; ++k) {
        CS_ASSERT(k < CS_CLI_KIT_MAX_FAB_FILES);
        nm[n++] = more[k];
    }
    nm[n] = NULL;
    cs_atomic_dir *out = cs_atomic_dir_open(dir, nm, err);
    cs_atomic_file *f = out ? cs_atomic_open(cs_atomic_dir_file(out, 0), err) : NULL;
    if (f) json(ctx, f, err);
    if (out && (!f || cs_atomic_commit(&f, err) != CS_OK)) cs_atomic_dir_abort(&out);
    return out;
}

cs_kit_projection *cs_cli_kit_onto(const char *kit_path, const char *design, int64_t nvars, int64_t nel,
                                   const cs_kit_element *el, double weight, const double *qt, cs_kit_file **kit,
                                   cs_error *err)
{
    if (!(*kit = cs_kit_file_load(kit_path, err))) return NULL;
    int64_t nparts[CS_KIT_NKINDS];
    for (int kind = 0; kind < CS_KIT_NKINDS; ++kind) nparts[kind] = cs_kit_file_nparts(*kit, (cs_kit_kind)kind);
    cs_kit_projection *pr = cs_kit_project_create(nvars, nel, el, nparts, cs_kit_file_values(*kit),
                                                  cs_kit_file_length_scale(*kit), weight, qt, err);
    if (!pr) {
        char msg[sizeof err->message];
        snprintf(msg, sizeof msg, "%s", err->message);
        cs_error_set(err, err->status, "%s onto %s: %s", design, kit_path, msg);
    }
    return pr;
}
