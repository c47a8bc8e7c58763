/* Fuzz harness of the cshell.linkage/1 reader (see fuzz/fuzz.h): parsing checks the
 * topology and builds the linkage (restoring a saved state); an accepted file is also
 * written back and read again. */
#include "cshell/linkage_format.h"
#include "fuzz.h"

int csi_fuzz_linkage(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_linkage_file *f = cs_linkage_file_parse(text, "fuzz.json", &err);
    csi_fuzz_check("linkage", f ? CS_OK : err.status, &err);
    cs_linkage *lk = f ? cs_linkage_file_create(f, &err) : NULL;
    if (f) csi_fuzz_check("linkage create", lk ? CS_OK : err.status, &err);
    char *out = lk ? cs_linkage_file_json(f, lk, NULL, &err) : NULL;
    if (lk) csi_fuzz_check("linkage write", out ? CS_OK : err.status, &err);
    if (out) {
        cs_linkage_file *again = cs_linkage_file_parse(out, "written.json", &err);
        csi_fuzz_check("linkage reread", again ? CS_OK : err.status, &err);
        cs_linkage_file_destroy(&again);
    }
    cs_free(out);
    cs_linkage_destroy(&lk);
    cs_linkage_file_destroy(&f);
    cs_free(text);
    return 0;
}
