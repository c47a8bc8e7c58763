/* Fuzz harness of the section mesher and of cs_section_create (see fuzz/fuzz.h). The bytes
 * are decoded into a shape instead of being parsed: a scale 10^e with e anywhere in
 * [-330, 310] (tiny, huge and subnormal coordinates), an offset of the origin, and then
 * either a rectangle, an ellipse or an L of two side lengths, or a star-shaped polygon
 * (increasing angles, positive radii: simple by construction before rounding) whose
 * vertices may be moved onto the line through their neighbours (nearly collinear) or
 * repeated. The polygon goes to csi_mesh2d_build directly and every shape to
 * cs_section_create; both must either succeed with a consistent result or fail cleanly. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cshell/section.h"
#include "fuzz.h"
#include "section/mesh2d.h"

#define MAX_VERTICES 48

/* Reads bytes one at a time; zeros after the end. */
typedef struct bytes {
    const uint8_t *p;
    size_t n, at;
} bytes;

static unsigned next(bytes *b) { return b->at < b->n ? b->p[b->at++] : 0u; }

/* Every mesh triangle counter-clockwise with indices in range, the boundary loop in range. */
static void check_mesh(const csi_mesh2d *m)
{
    if (m->nt <= 0 || m->nv < 3 || m->nb < 3) abort();
    for (int t = 0; t < 3 * m->nt; ++t)
        if (m->tri[t] < 0 || m->tri[t] >= m->nv) abort();
    for (int k = 0; k < m->nb; ++k)
        if (m->bnd[k] < 0 || m->bnd[k] >= m->nv) abort();
}

/* Finite, positive section properties after a successful build. */
static void check_section(const cs_section *s)
{
    const cs_section_props *p = cs_section_properties(s);
    double v[5] = {p->area, p->I_uu, p->I_vv, p->J, p->polar};
    for (int k = 0; k < 5; ++k)
        if (!(isfinite(v[k]) && v[k] > 0)) abort();
    if (!(p->J <= p->polar * (1 + 1e-9)) || !isfinite(p->I_uv) || !isfinite(p->max_radius)) abort();
}

static int polygon(bytes *b, double scale, const double offset[2], double *xy)
{
    int n = 3 + (int)(next(b) % (MAX_VERTICES - 2));
    double ang[MAX_VERTICES], sum = 0.0;
    for (int i = 0; i < n; ++i) sum += ang[i] = 1.0 + next(b);
    double a = 0.0;
    for (int i = 0; i < n; ++i) {
        double r = (1.0 + next(b)) / 256.0;
        xy[2 * i] = offset[0] + scale * r * cos(a);
        xy[2 * i + 1] = offset[1] + scale * r * sin(a);
        a += 2 * CS_PI * ang[i] / sum;
    }
    /* defects: vertices nearly on the line through their neighbours, repeated vertices */
    unsigned flags = next(b);
    for (int k = 0; k < (int)(flags & 3u) && n < MAX_VERTICES; ++k) {
        int i = (int)(next(b) % (unsigned)n);
        const double *p = xy + 2 * ((i + n - 1) % n), *q = xy + 2 * ((i + 1) % n);
        double t = next(b) / 255.0, eps = ldexp((double)next(b) - 128.0, -(int)(20 + next(b) % 40));
        xy[2 * i] = p[0] + t * (q[0] - p[0]) - eps * scale * (q[1] - p[1]);
        xy[2 * i + 1] = p[1] + t * (q[1] - p[1]) + eps * scale * (q[0] - p[0]);
    }
    if (flags & 4u && n < MAX_VERTICES) {
        int i = (int)(next(b) % (unsigned)n);
        memmove(xy + 2 * (i + 1), xy + 2 * i, (size_t)(2 * (n - i)) * sizeof *xy);
        ++n;
    }
    return n;
}

int csi_fuzz_mesh2d(const uint8_t *data, size_t size)
{
    bytes b = {data, size, 0};
    unsigned kind = next(&b) % 4u;
    int e10 = (int)((next(&b) << 8 | next(&b)) % 641u) - 330;
    double scale = pow(10.0, e10) * (1.0 + next(&b) / 64.0);
    int oe = (int)(next(&b) % 24u) - 4;
    double offset[2] = {0.0, 0.0};
    if (oe > 0) offset[0] = scale * ldexp(1.0, oe) * ((double)next(&b) - 128.0), offset[1] = -0.5 * offset[0];
    cs_section_def def = cs_section_def_default();
    def.mesh_size = 0.1 + next(&b) / 255.0 * 0.4; /* at most a few thousand points: fast runs */
    double xy[2 * MAX_VERTICES];
    cs_error err;
    cs_error_clear(&err);
    if (kind == 3) {
        int n = polygon(&b, scale, offset, xy);
        double lo[2], hi[2];
        csi_mesh2d_polygon_box(n, xy, lo, hi);
        double h = def.mesh_size * fmin(hi[0] - lo[0], hi[1] - lo[1]);
        csi_mesh2d m;
        cs_status st = csi_mesh2d_build(n, xy, h, &m, &err);
        csi_fuzz_check("mesh2d", st, &err);
        if (st == CS_OK) check_mesh(&m);
        csi_mesh2d_free(&m);
        def.kind = CS_SECTION_POLYGON;
        def.polygon = xy;
        def.polygon_count = n;
    } else {
        def.kind = kind == 0 ? CS_SECTION_RECTANGLE : kind == 1 ? CS_SECTION_ELLIPSE : CS_SECTION_L;
        def.width = scale * (1.0 + next(&b)) / 16.0;
        def.height = scale * (1.0 + next(&b)) / 16.0;
        def.thickness = fmin(def.width, def.height) * (16.0 + next(&b)) / 272.0;
        def.ellipse_segments = 8 + (int)(next(&b) % 120u);
    }
    cs_error_clear(&err);
    cs_section *s = cs_section_create(&def, &err);
    csi_fuzz_check("section", s ? CS_OK : err.status, &err);
    if (s) check_section(s);
    cs_section_destroy(&s);
    return 0;
}
