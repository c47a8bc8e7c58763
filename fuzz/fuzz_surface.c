/* Fuzz harness of the surface reader (see fuzz/fuzz.h): the bytes are a cshell.surface/1 text. A
 * patch that is read must evaluate to finite points inside its control net's box (a B-spline
 * patch is a convex combination of its control points, also a rational one with positive
 * weights), sample into a mesh or refuse cleanly, and read back from its written text to the same
 * doubles. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/surface_format.h"
#include "fuzz.h"

static void surface_fail(const char *what, double u, double v)
{
    fprintf(stderr, "fuzz surface: %s at (u, v) = (%.17g, %.17g)\n", what, u, v);
    abort();
}

static void check_patch(const cs_surface *s)
{
    double lo[3], hi[3];
    cs_surface_bbox(s, lo, hi);
    for (int k = 0; k < 25; ++k) {
        double u = (k % 5) / 4.0, v = (k / 5) / 4.0, x[3];
        cs_surface_position(s, u, v, x);
        for (int c = 0; c < 3; ++c) {
            double tol = 1e-9 * fmax(fabs(lo[c]), fabs(hi[c]));
            if (!isfinite(x[c]) || x[c] < lo[c] - tol || x[c] > hi[c] + tol)
                surface_fail("a point is not finite or outside the control points' box", u, v);
        }
    }
    cs_error err;
    cs_error_clear(&err);
    cs_trimesh *m = cs_surface_mesh(s, 3, 3, &err);
    csi_fuzz_check("surface mesh", m ? CS_OK : err.status, &err);
    cs_trimesh_destroy(&m);
    char *text = cs_surface_format_text(s, "fuzz", NULL, &err);
    csi_fuzz_check("surface writer", text ? CS_OK : err.status, &err);
    cs_surface *b = text ? cs_surface_parse(text, "written.json", &err) : NULL;
    if (text && !b) surface_fail("the written text does not read back", 0, 0);
    if (b) {
        size_t np = (size_t)(cs_surface_ncontrol(s, 0) * cs_surface_ncontrol(s, 1));
        if (memcmp(cs_surface_points(s), cs_surface_points(b), 3 * np * sizeof(double)))
            surface_fail("the written control points read back differently", 0, 0);
    }
    cs_surface_destroy(&b);
    cs_free(text);
}

int csi_fuzz_surface(const uint8_t *data, size_t size)
{
    char *text = csi_fuzz_text(data, size);
    cs_error err;
    cs_error_clear(&err);
    cs_surface *s = cs_surface_parse(text, "surface.json", &err);
    csi_fuzz_check("surface", s ? CS_OK : err.status, &err);
    if (s) check_patch(s);
    cs_surface_destroy(&s);
    cs_free(text);
    return 0;
}
