/* Shared between the fabrication files (src/fab): packing, engraving text, growing point lists. */
#ifndef CSHELL_FAB_INTERNAL_H
#define CSHELL_FAB_INTERNAL_H

#include "cshell/fab.h"

/* Pack the beams of l (already built, each turned end to end horizontal) on sheets of def's size, the
 * beams of each sheet thickness on sheets of their own (cshell/fab.h design note): sets every beam's
 * sheet and placement, l->nsheets, l->sheet_area, l->sheet_thickness, l->width, l->height. */
cs_status csi_fab_pack(cs_cut_layout *l, const cs_cut_def *def, cs_error *err);
/* Nest n outlines of l (each end to end horizontal) on sheets of width x height mm (height 0: one
 * strip of unbounded height) with gap between them and along the edges, in the given order (beam
 * indices, largest first), each tried at quarter turns of its end to end position and of angle[b]
 * (rad, its smallest fitting box, which fits the bed): sets those beams' sheet (from 0) and
 * placement, and *nsheets, the sheets used. */
cs_status csi_fab_nest(cs_cut_layout *l, const int64_t *order, int64_t n, const double *angle, double width,
                       double height, double gap, int64_t *nsheets, cs_error *err);
/* Outline (the sides at the half width h(s): half, widened around the holes by def's widen; the
 * ends capped as def says), area, arc length, curvature and near-approach figures and engraved
 * labels of beam bm from its centreline (m points, mm): its name (bm->label) at the middle of the
 * longest stretch between holes and ends, then beside every hole j (at arc length joint_s[j], njs
 * of them) hole_text[j] (skipped when empty; NULL: bm->joint_id[j]) when def engraves joint labels
 * and has holes (cshell/fab.h design note). With bm->closed the centreline is a ring's, ending on
 * its first point again: two loops (outline, inner), no caps, the joints' distances around it. */
cs_status csi_fab_outline(const cs_cut_def *def, double half, const double *line, int64_t m, const double *joint_s,
                          int64_t njs, const char *const *hole_text, cs_cut_beam *bm, cs_error *err);
/* Rotate beam b by angle (rad) about the origin, then translate by (dx, dy); updates its bbox. */
void csi_fab_move(cs_cut_beam *b, double angle, double dx, double dy);

/* Per joint ID (*njoints of them, from 0 to the largest ID): the unit tangents of its A and B beams,
 * its position in the flat design and where it is on each beam (-1 at its start, 1 at its end, 0
 * between): 8 numbers (tA, tB, p, eA, eB; zeros for IDs no beam has). NULL when out of memory;
 * the caller frees. */
double *csi_fab_joint_tangents(const cs_cut_layout *l, int64_t *njoints);

/* Single-stroke text (docs/formats.md "Engraving font"): calls emit once per stroke with its points
 * in sheet coordinates (label centred on lb->at, turned by lb->angle_deg). Characters outside the
 * font ('0'-'9', 'A'-'Z', '-', space) are skipped. Returns false when emit does. */
bool csi_fab_stroke_text(const cs_cut_label *lb, bool (*emit)(void *ctx, const double *xy, int n), void *ctx);
/* A text angle (degrees) folded into (-90, 90], so that the text reads left to right. */
double csi_fab_upright(double deg);
/* Width of a stroke-font text of cap height h (mm). */
double csi_fab_stroke_width(const char *text, double h);

#endif
