/* cshell — internals shared by the layout families, planar maps and topology edits. */
#ifndef CS_DESIGN_PLANAR_MAP_H
#define CS_DESIGN_PLANAR_MAP_H

#include "cshell/design_family.h"

/* Allocate L's arrays (zeroed) for the given sizes; false when out of memory (L freed). */
bool csi_layout_alloc(cs_layout *L, int64_t nnodes, int64_t ncurves, int64_t ncurve_nodes, int64_t k,
                     int64_t ntris);
/* Point the curve views into curve_nodes (after curve_start is filled); a curve whose first node
 * is repeated at its end (at least 3 nodes) is closed. */
void csi_layout_finish(cs_layout *L);
/* Whether curve c of L is closed (its first node repeated at its end, cs_layout). */
bool csi_layout_curve_closed(const cs_layout *L, int64_t c);
/* Offsets (k) of a segment whose rest curve is the polyline pts (npts points, first and last
 * = the segment's nodes): at each chord fraction f_i = i/(k+1), the signed distance along the
 * chord's left normal of the first polyline point whose chord projection reaches f_i. */
void csi_layout_fit_offsets(int64_t npts, const double *pts, int64_t k, double *off);
/* Pointwise map applied to a layout: nodes and (through the sampled rest curves) offsets. */
typedef cs_status (*csi_layout_point_map)(void *ctx, int64_t n, const double *in, double *out, cs_error *err);
cs_status csi_layout_map_points(cs_layout *L, csi_layout_point_map map, void *ctx, cs_error *err);

#endif
