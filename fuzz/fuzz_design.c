/* Fuzz harness of the cshell.design/1 reader (see fuzz/fuzz.h): parsing builds the design
 * and checks its flat linkage; an accepted file also gives its linkage file. */
#include "cshell/design_format.h"
#include "fuzz.h"

int csi_fuzz_design(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_design_file *f = cs_design_file_parse(text, "fuzz.json", &err);
    csi_fuzz_check("design", f ? CS_OK : err.status, &err);
    cs_linkage_file *lf = f ? cs_design_file_linkage(f, &err) : NULL;
    if (f) csi_fuzz_check("design linkage", lf ? CS_OK : err.status, &err);
    cs_linkage_file_destroy(&lf);
    cs_design_file_destroy(&f);
    cs_free(text);
    return 0;
}
