/* Fuzz harness of the ElasticRods cross-section JSON reader (see fuzz/fuzz.h): the bytes are
 * the cross-section file, read alone and then as the section of a fixed small OBJ line graph
 * (two rods crossing at two joints), which meshes the section and builds the linkage. */
#include "cshell/linkage_format.h"
#include "cshell/section_json.h"
#include "fuzz.h"

static const char obj[] = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nv 1 -1 0\nv 1 1 0\nv 2 -1 0\nv 2 1 0\n"
                          "l 1 2 3 4\nl 5 2 6\nl 7 3 8\n";

int csi_fuzz_section_json(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_section_json sj;
    cs_status st = cs_section_json_parse(text, "section.json", &sj, &err);
    csi_fuzz_check("section json", st, &err);
    if (st == CS_OK) {
        cs_linkage_file *f = cs_linkage_file_from_obj_text(obj, "fixed.obj", text, "section.json", &err);
        csi_fuzz_check("section json linkage", f ? CS_OK : err.status, &err);
        cs_linkage_file_destroy(&f);
    }
    cs_free(text);
    return 0;
}
