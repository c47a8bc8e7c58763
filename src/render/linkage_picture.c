/* The picture of a linkage state (see include/cshell/linkage_picture.h). */
#include <math.h>
#include <string.h>

#include "cshell/linkage_picture.h"
#include "cshell/stress.h"

cs_linkage_picture_def cs_linkage_picture_def_default(void)
{
    cs_linkage_picture_def d;
    memset(&d, 0, sizeof d);
    d.scalar_label = "von Mises stress (MPa)";
    d.scalar_unit = 1e6;
    d.scalar_floor = 1e3;
    d.views = 1;
    return d;
}

cs_status cs_linkage_picture_png(const char *path, const cs_linkage *lk, const double *values,
                                 const cs_linkage_picture_def *def, cs_error *err)
{
    cs_linkage_picture_def d = def ? *def : cs_linkage_picture_def_default();
    int64_t ns = cs_linkage_nsegments(lk), total = 0;
    if (ns < 1) return cs_error_set(err, CS_ERR_INVALID, "%s: the linkage has no segments", path);
    for (int64_t s = 0; s < ns; ++s) total += cs_rod_nvars(cs_linkage_segment_rod(lk, s));
    int64_t ng = d.ghost ? ns : 0;
    cs_render_polyline *pl = cs_calloc((size_t)(ns + ng), sizeof *pl);
    double *x = cs_malloc(sizeof(double) * (size_t)total);
    if (!pl || !x) {
        cs_free(pl), cs_free(x);
        return cs_error_set(err, CS_ERR_NOMEM, "out of memory");
    }
    double tube = 0; /* the section's width: its outline's extent along d1 (u) */
    if (d.section) {
        const double *uv = NULL;
        int m = cs_section_outline(d.section, &uv);
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < m; ++k) lo = fmin(lo, uv[2 * k]), hi = fmax(hi, uv[2 * k]);
        if (m > 0) tube = hi - lo;
    }
    int64_t ox = 0, ov = 0;
    for (int64_t s = 0; s < ns; ++s) {
        const cs_rod *rod = cs_linkage_segment_rod(lk, s);
        int64_t nv = cs_rod_nvertices(rod);
        memcpy(x + ox, cs_linkage_segment_state(lk, s), sizeof(double) * (size_t)cs_rod_nvars(rod));
        if (ng) /* the ghost first, so that the state is drawn over it */
            pl[s] = (cs_render_polyline){.count = nv, .points = d.ghost + ox, .color = {0.75, 0.75, 0.75}, .width = 1.5};
        pl[ng + s] = (cs_render_polyline){.count = nv, .points = x + ox, .values = values + ov, .width = 3,
                                          .tube_width = tube};
        ox += cs_rod_nvars(rod), ov += nv;
    }
    double vmax = d.scalar_min;
    for (int64_t k = 0; k < ov; ++k) vmax = fmax(vmax, values[k]);
    bool negligible = !(vmax > d.scalar_floor); /* no bar: its 0 .. floor labels would show round-off */
    cs_render_scene sc = {.title = d.title, .subtitle = d.subtitle, .npolylines = ns + ng, .polylines = pl,
                          .scalar_label = negligible ? NULL : d.scalar_label, .scalar_unit = d.scalar_unit,
                          .scalar_min = d.scalar_min,
                          .scalar_max = d.scalar_max > d.scalar_min ? d.scalar_max : fmax(vmax, d.scalar_floor),
                          .dimensions = d.section != NULL};
    cs_render_def rd = cs_render_def_default();
    if (d.top) rd.azimuth_deg = -90, rd.elevation_deg = 90;
    rd.views = d.views;
    cs_status st = cs_render_polylines_png(path, &sc, &rd, err);
    cs_free(pl), cs_free(x);
    return st;
}
