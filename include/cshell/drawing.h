/* cshell — planar curve networks drawn in CAD: DXF and SVG drawings read as polylines, and the
 * C-shell design they describe (`cshell import`, docs/formats.md "Drawings").
 *
 * Design note. A drawing is a set of curves, each one entity: DXF LINE, LWPOLYLINE, POLYLINE
 * (with its VERTEXes) and ARC (sampled every 2 degrees at most); SVG <path> (M/L/H/V/C/Z, also
 * relative) and <polyline>/<polygon>, cubic Béziers sampled at 16 points. Units: DXF
 * millimetres unless $INSUNITS says centimetres (5) or metres (6); SVG user units are
 * millimetres, y down (turned y up). Curves whose ends meet within the tolerance, two at a
 * point, are joined into one curve. Where two curves cross (or one ends on another, within the
 * tolerance) is a joint; a curve's ends that are no joint are free ends. The curves are split
 * into two families by two-colouring the crossings (an odd cycle is an error naming a curve).
 * Two meetings of the same two curves within 4 tolerances are one joint.
 * Each segment between two nodes of a curve gets k control points at chord fractions i/(k+1),
 * offset along the chord's normal to the drawn curve (cshell/design.h). Coordinates of the
 * design: metres. */
#ifndef CSHELL_DRAWING_H
#define CSHELL_DRAWING_H

#include "cshell/base.h"
#include "cshell/design.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One drawn curve: a polyline (m) and what it was ("LWPOLYLINE at line 40"). */
typedef struct cs_drawing_curve {
    int64_t npoints;
    double *xy; /* 2 npoints */
    char what[64];
} cs_drawing_curve;

typedef struct cs_drawing {
    int64_t ncurves;
    cs_drawing_curve *curves;
} cs_drawing;

/* Most points and curves of a drawing (the import compares curves and their segments pairwise). */
#define CS_DRAWING_MAX_POINTS 1000000
#define CS_DRAWING_MAX_CURVES 20000

/* Read DXF or SVG text (source names it in messages) into out (free with cs_drawing_free).
 * CS_ERR_PARSE for malformed input, with the line; CS_ERR_INVALID for a drawing without curves. */
cs_status cs_drawing_parse_dxf(const char *text, const char *source, cs_drawing *out, cs_error *err);
cs_status cs_drawing_parse_svg(const char *text, const char *source, cs_drawing *out, cs_error *err);
/* Read a .dxf or .svg file (by its extension); CS_ERR_IO when it cannot be read. */
cs_status cs_drawing_load(const char *path, cs_drawing *out, cs_error *err);
void cs_drawing_free(cs_drawing *d);

/* The design of a drawing: nodes (m), curves, offsets (k per segment), family of every curve. */
typedef struct cs_drawing_design {
    int64_t nnodes, ncurves, control_points, njoints;
    double *xy;               /* 2 nnodes */
    cs_design_curve *curves;  /* ncurves (nodes arrays owned) */
    double *offsets;          /* k nsegments, curve by curve */
    int *family;              /* ncurves: 0 = A, 1 = B */
} cs_drawing_design;

/* The curve network of d as a design (out: free with cs_drawing_design_free): joints where
 * curves cross, within tol (m, > 0), k >= 1 control points per segment. CS_ERR_INVALID naming
 * the curve for: a curve that crosses itself or no other curve, a closed curve, three curves
 * at one point, two joints of a curve closer than tol, and curves that are not two families. */
cs_status cs_drawing_to_design(const cs_drawing *d, double tol, int64_t k, cs_drawing_design *out, cs_error *err);
void cs_drawing_design_free(cs_drawing_design *g);

#ifdef __cplusplus
}
#endif
#endif
