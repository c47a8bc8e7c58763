/* Test helper shared by the mesh, mesh-file and target tests: generated triangle meshes. */
#ifndef CS_TEST_MESH_GEN_H
#define CS_TEST_MESH_GEN_H

#include "cshell/trimesh.h"
#include "test_util.h"

/* A generated mesh: its arrays (cs_malloc'd) and a definition pointing at them. */
typedef struct test_mesh {
    int64_t nv, nt;
    double *v, *uv;
    int64_t *t;
    cs_trimesh_def def;
} test_mesh;

/* Unit sphere as latitude-longitude grid (nlat ≥ 2 bands, nlon ≥ 3 sectors, a pole vertex at
 * each end), every vertex's radius multiplied by 1 + bump·U(−1, 1); uv = (longitude, latitude)
 * fractions. */
test_mesh test_mesh_sphere(int nlat, int nlon, double bump, cs_test_rng *rng);
/* Height field z = amp·sin(3x)·cos(2y) + noise·U(−1, 1) over [0, lx] × [0, ly], nx × ny cells of two
 * triangles, uv = (x / lx, y / ly). */
test_mesh test_mesh_heightfield(int nx, int ny, double lx, double ly, double amp, double noise, cs_test_rng *rng);
/* n needle triangles fanned around the origin in the plane z = 0: apex (0, 0, 0), rim points at
 * radius 1 and angles k·angle (k = 0..n); no uvs. */
test_mesh test_mesh_fan(int n, double angle);
/* Free the arrays. */
void test_mesh_free(test_mesh *m);
/* cs_trimesh_create of the mesh; fails the test on an error. */
cs_trimesh *test_mesh_create(const test_mesh *m);

#endif
