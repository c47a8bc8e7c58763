/* Generated triangle meshes for the tests (see mesh_gen.h). */
#include "mesh_gen.h"

#include <string.h>

static test_mesh alloc_mesh(int64_t nv, int64_t nt, bool uv)
{
    test_mesh m = {.nv = nv, .nt = nt};
    m.v = cs_malloc((size_t)nv * 3 * sizeof *m.v);
    m.t = cs_malloc((size_t)nt * 3 * sizeof *m.t);
    m.uv = uv ? cs_malloc((size_t)nv * 2 * sizeof *m.uv) : NULL;
    assert_true(m.v && m.t && (!uv || m.uv));
    m.def = cs_trimesh_def_default();
    m.def.nvertices = nv, m.def.vertices = m.v, m.def.ntriangles = nt, m.def.triangles = m.t, m.def.uvs = m.uv;
    return m;
}

static void set_tri(int64_t *t, int64_t a, int64_t b, int64_t c) { t[0] = a, t[1] = b, t[2] = c; }

test_mesh test_mesh_sphere(int nlat, int nlon, double bump, cs_test_rng *rng)
{
    int64_t nv = 2 + (int64_t)(nlat - 1) * nlon, nt = 2 * (int64_t)nlon * (nlat - 1);
    test_mesh m = alloc_mesh(nv, nt, true);
    /* vertex 0: south pole, then rings 1..nlat-1, last: north pole */
    for (int64_t i = 0; i < nv; ++i) {
        double lat, lon;
        if (i == 0) lat = -CS_PI / 2, lon = 0;
        else if (i == nv - 1) lat = CS_PI / 2, lon = 0;
        else {
            int64_t ring = (i - 1) / nlon + 1, k = (i - 1) % nlon;
            lat = -CS_PI / 2 + CS_PI * (double)ring / nlat, lon = 2 * CS_PI * (double)k / nlon;
        }
        double r = 1 + bump * cs_test_uniform(rng, -1, 1);
        m.v[3 * i] = r * cos(lat) * cos(lon), m.v[3 * i + 1] = r * cos(lat) * sin(lon), m.v[3 * i + 2] = r * sin(lat);
        m.uv[2 * i] = lon / (2 * CS_PI), m.uv[2 * i + 1] = lat / CS_PI + 0.5;
    }
    int64_t *t = m.t;
#define RING(r, k) (1 + (int64_t)((r) - 1) * nlon + ((k) % nlon))
    for (int k = 0; k < nlon; ++k, t += 3) set_tri(t, 0, RING(1, k + 1), RING(1, k));
    for (int r = 1; r < nlat - 1; ++r)
        for (int k = 0; k < nlon; ++k, t += 6) {
            set_tri(t, RING(r, k), RING(r, k + 1), RING(r + 1, k + 1));
            set_tri(t + 3, RING(r, k), RING(r + 1, k + 1), RING(r + 1, k));
        }
    for (int k = 0; k < nlon; ++k, t += 3) set_tri(t, nv - 1, RING(nlat - 1, k), RING(nlat - 1, k + 1));
#undef RING
    assert_true(t == m.t + 3 * nt);
    return m;
}

test_mesh test_mesh_heightfield(int nx, int ny, double lx, double ly, double amp, double noise, cs_test_rng *rng)
{
    int64_t nv = (int64_t)(nx + 1) * (ny + 1), nt = 2 * (int64_t)nx * ny;
    test_mesh m = alloc_mesh(nv, nt, true);
    for (int j = 0; j <= ny; ++j)
        for (int i = 0; i <= nx; ++i) {
            int64_t k = (int64_t)j * (nx + 1) + i;
            double x = lx * i / nx, y = ly * j / ny;
            m.v[3 * k] = x, m.v[3 * k + 1] = y;
            m.v[3 * k + 2] = amp * sin(3 * x) * cos(2 * y) + noise * cs_test_uniform(rng, -1, 1);
            m.uv[2 * k] = (double)i / nx, m.uv[2 * k + 1] = (double)j / ny;
        }
    int64_t *t = m.t;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i, t += 6) {
            int64_t a = (int64_t)j * (nx + 1) + i, b = a + 1, c = a + nx + 2, d = a + nx + 1;
            set_tri(t, a, b, c);
            set_tri(t + 3, a, c, d);
        }
    return m;
}

test_mesh test_mesh_fan(int n, double angle)
{
    test_mesh m = alloc_mesh(n + 2, n, false);
    memset(m.v, 0, 3 * sizeof *m.v);
    for (int k = 0; k <= n; ++k) {
        m.v[3 * (k + 1)] = cos(k * angle), m.v[3 * (k + 1) + 1] = sin(k * angle), m.v[3 * (k + 1) + 2] = 0;
        if (k < n) set_tri(m.t + 3 * k, 0, k + 1, k + 2);
    }
    return m;
}

void test_mesh_free(test_mesh *m)
{
    cs_free(m->v), cs_free(m->t), cs_free(m->uv);
    memset(m, 0, sizeof *m);
}

cs_trimesh *test_mesh_create(const test_mesh *m)
{
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *mesh = cs_trimesh_create(&m->def, &err);
    if (!mesh) fail_msg("cs_trimesh_create: %s", err.message);
    return mesh;
}
