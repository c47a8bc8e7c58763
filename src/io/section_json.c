/* ElasticRods cross-section JSON ({"type", "young", "poisson", "params"}) to a section
 * definition plus material constants; strict (unknown keys, wrong types, bad values fail). */
#include <stdlib.h>
#include <string.h>

#include "cshell/io.h"
#include "cshell/section_json.h"
#include "io/json_read.h"

cs_status cs_section_json_parse(const char *text, const char *source, cs_section_json *out, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!out) return cs_error_set(err, CS_ERR_INVALID, "cross-section JSON: output is NULL");
    const char *src = source ? source : "<cross-section>";
    if (!text) return cs_error_set(err, CS_ERR_INVALID, "%s: text is NULL", src);
    csi_json_reader r;
    csi_json_init(&r, src, err);
    json_t *root = csi_json_parse(&r, text);
    if (!root) return err ? err->status : CS_ERR_PARSE;
    static const char *const keys[] = {"type", "young", "poisson", "params", NULL};
    cs_section_json o = {cs_section_def_default(), 0, 0};
    const char *type = NULL;
    double params[2];
    cs_status st = csi_json_check_object(&r, root, keys);
    if (st == CS_OK) st = csi_json_string(&r, root, "type", true, &type);
    if (st == CS_OK && strcmp(type, "Rectangle") != 0)
        st = csi_json_fail_key(&r, "type", CS_ERR_PARSE, "unsupported cross-section type \"%s\" (only \"Rectangle\")",
                            type);
    if (st == CS_OK) st = csi_json_positive(&r, root, "young", true, &o.young);
    if (st == CS_OK) st = csi_json_number(&r, root, "poisson", true, &o.poisson);
    if (st == CS_OK && !(o.poisson > -1.0 && o.poisson < 0.5))
        st = csi_json_fail_key(&r, "poisson", CS_ERR_PARSE, "must be in (-1, 0.5) (got %g)", o.poisson);
    if (st == CS_OK) st = csi_json_vector(&r, root, "params", true, 2, params);
    if (st == CS_OK && !(params[0] > 0 && params[1] > 0))
        st = csi_json_fail_key(&r, "params", CS_ERR_PARSE, "rectangle width and height must be positive (got %g, %g)",
                            params[0], params[1]);
    json_decref(root);
    if (st != CS_OK) return st;
    o.section.kind = CS_SECTION_RECTANGLE;
    o.section.width = params[0], o.section.height = params[1];
    *out = o;
    return CS_OK;
}

cs_status cs_section_json_load(const char *path, cs_section_json *out, cs_error *err)
{
    cs_error scratch; /* err may be NULL: a failed creator below reports its status in it */
    if (!err) err = &scratch;
    if (!path) return cs_error_set(err, CS_ERR_INVALID, "cross-section JSON: path is NULL");
    char *text = cs_read_file(path, NULL, err);
    if (!text) return err ? err->status : CS_ERR_IO;
    cs_status st = cs_section_json_parse(text, path, out, err);
    cs_free(text);
    return st;
}
