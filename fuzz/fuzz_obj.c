/* Fuzz harness of the OBJ line-graph import (see fuzz/fuzz.h): the bytes are the OBJ text,
 * imported with a fixed ElasticRods cross-section into a linkage file (rods found through
 * the crossings, topology checked, linkage built). */
#include "cshell/linkage_format.h"
#include "fuzz.h"

static const char section[] = "{\"type\": \"Rectangle\", \"young\": 20000, \"poisson\": 0.3, \"params\": [0.02, 0.002]}";

int csi_fuzz_obj(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_linkage_file *f = cs_linkage_file_from_obj_text(text, "fuzz.obj", section, "section.json", &err);
    csi_fuzz_check("obj", f ? CS_OK : err.status, &err);
    cs_linkage_file_destroy(&f);
    cs_free(text);
    return 0;
}
