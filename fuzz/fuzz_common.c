/* Shared checks of the fuzz harnesses (see fuzz/fuzz.h). */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/trimesh.h"
#include "fuzz.h"

char *csi_fuzz_text(const uint8_t *data, size_t size)
{
    char *t = cs_malloc(size + 1);
    if (!t) abort();
    if (size) memcpy(t, data, size);
    t[size] = '\0';
    return t;
}

void csi_fuzz_check(const char *reader, cs_status st, const cs_error *err)
{
    if (st == CS_OK) return;
    /* an error must be a fatal status with its one-line message */
    bool ok = st < 0 && err->status == st && err->message[0] != '\0';
    for (const char *c = err->message; ok && *c; ++c) ok = (unsigned char)*c >= 0x20 && *c != 0x7f;
    if (ok) return;
    fprintf(stderr, "fuzz %s: status %d (%s), reported %d: '%s'\n", reader, (int)st, cs_status_name(st),
            (int)err->status, err->message);
    abort();
}

static void mesh_fail(const char *reader, const char *what, const double x[3])
{
    fprintf(stderr, "fuzz %s: %s at (%.17g, %.17g, %.17g)\n", reader, what, x[0], x[1], x[2]);
    abort();
}

void csi_fuzz_check_mesh(const char *reader, const cs_trimesh *mesh)
{
    if (!mesh) return;
    const double *v = cs_trimesh_vertices(mesh);
    const int64_t *t = cs_trimesh_triangles(mesh);
    int64_t nt = cs_trimesh_ntriangles(mesh);
    cs_trimesh_hit h;
    for (int64_t i = 0; i < nt && i < 64; ++i) {
        const double *x = v + 3 * t[3 * i + i % 3];
        if (cs_trimesh_closest(mesh, x, &h, NULL) != CS_OK || h.sqdist != 0) mesh_fail(reader, "a corner is not on the mesh", x);
    }
    double lo[3], hi[3];
    cs_trimesh_bbox(mesh, lo, hi);
    for (int k = 0; k < 27; ++k) {
        /* the box's corners, edge midpoints, face centres and centre, and points 3 boxes out */
        double x[3];
        for (int a = 0, c = k; a < 3; ++a, c /= 3) {
            double f = (double)(c % 3) / 2;
            x[a] = lo[a] + f * (hi[a] - lo[a]) + (k % 2 ? 3 * (f - 0.5) * (hi[a] - lo[a]) : 0);
        }
        if (cs_trimesh_closest(mesh, x, &h, NULL) != CS_OK) continue; /* beyond 1e150: refused, fine */
        double sum = h.bary[0] + h.bary[1] + h.bary[2];
        bool ok = h.triangle >= 0 && h.triangle < nt && h.sqdist >= 0 && h.sqdist < INFINITY && fabs(sum - 1) < 1e-9;
        for (int a = 0; a < 3; ++a) ok = ok && isfinite(h.point[a]) && h.bary[a] >= 0;
        if (!ok) mesh_fail(reader, "a query returned an invalid hit", x);
    }
}
