/* Fuzz harness of the PLY surface reader (see fuzz/fuzz.h): the bytes are the PLY file (header
 * and ascii or binary data), read into a triangle mesh, whose closest-point queries are then
 * checked. Reading degenerate triangles as dropped reaches the dropping path too. */
#include "cshell/trimesh_format.h"
#include "fuzz.h"

int csi_fuzz_trimesh_ply(const uint8_t *data, size_t size)
{
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh_read_def opts = cs_trimesh_read_def_default();
    opts.drop_degenerate = size % 2 == 1;
    cs_trimesh *m = cs_trimesh_parse_ply_buffer(data, size, "surface.ply", &opts, &err);
    csi_fuzz_check("trimesh ply", m ? CS_OK : err.status, &err);
    csi_fuzz_check_mesh("trimesh ply", m);
    cs_trimesh_destroy(&m);
    return 0;
}
