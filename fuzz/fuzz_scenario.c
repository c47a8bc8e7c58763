/* Fuzz harness of the cshell.scenario/1 reader (see fuzz/fuzz.h): parsing builds every
 * section, rod and problem, so the whole input validation is exercised. */
#include "cshell/scenario_format.h"
#include "fuzz.h"

int csi_fuzz_scenario(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_scenario *s = cs_scenario_parse(text, "fuzz.json", &err);
    csi_fuzz_check("scenario", s ? CS_OK : err.status, &err);
    cs_scenario_destroy(&s);
    cs_free(text);
    return 0;
}
