/* Fuzz harness of the OBJ surface reader (see fuzz/fuzz.h): the bytes are the OBJ text, read
 * into a triangle mesh, whose closest-point queries are then checked. */
#include "cshell/trimesh_format.h"
#include "fuzz.h"

int csi_fuzz_trimesh_obj(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *m = cs_trimesh_parse_obj_text(text, "surface.obj", NULL, &err);
    csi_fuzz_check("trimesh obj", m ? CS_OK : err.status, &err);
    csi_fuzz_check_mesh("trimesh obj", m);
    cs_trimesh_destroy(&m);
    cs_free(text);
    return 0;
}
