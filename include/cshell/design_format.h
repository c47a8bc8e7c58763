/* cshell — design files ("cshell.design/1", docs/formats.md) and fabrication layouts of their
 * flat beams (laser-cut files: SVG, DXF R12, beam list CSV; thesis §3.8).
 *
 * Design note (reading). A design file holds planar nodes, curves (node lists), per-segment
 * offsets of the control points, the spline options (control_points k, edges_per_segment N),
 * one material and one section for every beam (the "materials" and "sections" objects read by
 * the shared readers, src/io/material_section.c, so the syntax matches the scenario and linkage
 * formats), and optional actuation, pin and deployment defaults. It is read strictly like the
 * linkage format: unknown keys are errors and each problem is one line
 * "<file>: <json.path>: <problem>" (CS_ERR_PARSE for syntax, types, missing or unknown keys;
 * CS_ERR_INVALID for values). Topology is checked here so that errors name the curve or node:
 * indices, a node twice on a curve, a node on three curves, a node on one curve but not at its
 * end, a node on no curve, curves that do not split into two families (the curve graph of
 * shared nodes must be bipartite). Loading builds the cs_design, its variables q and the edge
 * properties, and checks the flat linkage once (cs_design_to_linkage_def, then the linkage
 * reader on the equivalent cshell.linkage/1 text: `cshell deploy design.json` goes through
 * exactly that linkage).
 *
 * Design note (layout). Every curve is one beam, cut flat. Its centreline is the sampled rest
 * polyline of the curve (8 times oversampled, then subdivided to at most max_step), offset on
 * both sides by the half width h(s): half the section's in-plane width (its extent along u =
 * d1, the `width` of a rectangle: d2, the `height`, is the sheet thickness on the joint normal)
 * plus, around every joint of the beam, half of `widen` over the hole's radius, blended back to
 * the plain width by a cosine over one beam width on each side (clamped to 0.45 of the distance
 * to the next joint or end). Each offset point moves along the vertex normal (mean of the two
 * edge normals) by h / cos(half the turning angle), so that both sides stay at distance h from
 * the edges. The ends are closed by a half circle of radius h (round) or by a square cap that
 * extends the beam by h (square, like a stroke's square line cap), so that a hole at a beam end
 * is enclosed either way. The outline is one closed polygon (counter-clockwise, the closing
 * edge implicit); it has no self-intersections when the centreline's curvature radius stays
 * above h everywhere (min_radius > max h, reported per beam, and checked exactly by a segment
 * intersection test: self_intersecting). Beams are then laid out for cutting: each rotated so
 * that its end-to-end chord is horizontal, and packed in rows (family A first, then B) of at
 * most sheet_width, spaced by gap. Joint holes (circles) sit at every joint on every beam.
 * Units of a layout: millimetres. */
#ifndef CSHELL_DESIGN_FORMAT_H
#define CSHELL_DESIGN_FORMAT_H

#include "cshell/base.h"
#include "cshell/design.h"
#include "cshell/linkage_format.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_DESIGN_FORMAT "cshell.design/1"

typedef struct cs_design_file cs_design_file;

/* Read, parse and validate a cshell.design/1 file (CS_ERR_IO when it cannot be read). */
cs_design_file *cs_design_file_load(const char *path, cs_error *err);
/* Same from text; source names it in messages. */
cs_design_file *cs_design_file_parse(const char *text, const char *source, cs_error *err);
/* Free and null. */
void cs_design_file_destroy(cs_design_file **f);

/* The design (not thread-safe: evaluation uses its scratch), its variables q
 * (cs_design_nvars entries) and the edge properties of every beam. */
cs_design *cs_design_file_design(const cs_design_file *f);
const double *cs_design_file_q(const cs_design_file *f);
cs_rod_edge_props cs_design_file_props(const cs_design_file *f);
/* The file's name ("" when it has none). */
const char *cs_design_file_name(const cs_design_file *f);
/* Family (0 = A, 1 = B) of a curve: the two-colouring of the curve graph, curve 0 in A. */
int cs_design_file_family(const cs_design_file *f, int64_t curve);
/* In-plane beam width (m): the section outline's extent along u (d1); and its thickness along v. */
double cs_design_file_beam_width(const cs_design_file *f);
double cs_design_file_beam_thickness(const cs_design_file *f);

/* The flat linkage of the design as a loaded linkage file (owned by the caller): the
 * equivalent cshell.linkage/1 file (joints in node order of the joint nodes, one rod per
 * curve with its free ends, rest polylines from the sampled curves, the same materials,
 * sections, actuation, pin and deployment). */
cs_linkage_file *cs_design_file_linkage(const cs_design_file *f, cs_error *err);

/* Deploy hook: load path as a linkage file; a cshell.design/1 file (its "format") becomes its
 * flat linkage, anything else is read by cs_linkage_file_parse. */
cs_linkage_file *cs_design_or_linkage_load(const char *path, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Writing (src/io/design_write.c) */

/* A design to write: one material, one rectangular section for every beam, the nodes, curves
 * and offsets, optional actuation, pin and deployment defaults. */
typedef struct cs_design_write_def {
    const char *name, *description;   /* NULL = left out */
    const char *material_name;        /* default "beam" */
    double E, nu, density;            /* Pa, -, kg/m^3 (density <= 0: left out); default GFRP 26e9, 0.28, 1900 */
    const char *section_name;         /* default "beam" */
    double width, height;             /* rectangle (m): in-plane width, thickness; default 0.010, 0.0015 */
    int64_t control_points;           /* k, default 1 */
    int64_t edges_per_segment;        /* N, default 10 */
    int64_t nnodes;
    const double *xy;                 /* 2 nnodes (m) */
    int64_t ncurves;
    const cs_design_curve *curves;
    const double *offsets;            /* k nsegments (m), curve by curve; NULL = all 0 (left out) */
    int64_t nactuated;                /* actuation.nodes (0 = left out) */
    const int64_t *actuated;
    int64_t pin_node;                 /* -1 = left out */
    double deploy_angle_deg, deploy_delta_deg; /* NAN = left out */
    int deploy_steps;                 /* 0 = left out */
    double deploy_perturbation;       /* 0 = left out */
} cs_design_write_def;

cs_design_write_def cs_design_write_def_default(void);
/* The cshell.design/1 text of d (malloc'ed; deterministic: the same d gives the same bytes). */
char *cs_design_file_format_text(const cs_design_write_def *d, cs_error *err);
/* Format d, check the text with the reader (its error when it does not load: the file is not
 * written) and write it atomically to path. */
cs_status cs_design_file_write(const cs_design_write_def *d, const char *path, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Fabrication layout */

typedef struct cs_cut_def {
    double hole_diameter; /* joint hole diameter (mm), default 3; 0 = no holes; < beam width */
    double widen;         /* extra beam width at the joints (mm), default 0 */
    bool square_ends;     /* square caps instead of round ones; default false */
    double max_step;      /* longest centreline step (mm), default 0.5 */
    double sheet_width;   /* row length of the packing (mm), default 600 */
    double gap;           /* spacing between packed beams (mm), default 5 */
} cs_cut_def;

cs_cut_def cs_cut_def_default(void);

/* One beam (one curve), in sheet coordinates (mm). */
typedef struct cs_cut_beam {
    int64_t curve;     /* curve index = beam id */
    int family;        /* 0 = A, 1 = B */
    char label[24];    /* "A3": family letter and curve index */
    int64_t npoints;   /* outline vertices (closed polygon, closing edge implicit, CCW) */
    double *outline;   /* 2 npoints */
    int64_t nholes;    /* joints on the curve */
    double *holes;     /* 2 nholes: hole centres */
    double length;     /* centreline arc length (mm) */
    double bbox[4];    /* outline bounding box: x min, y min, x max, y max (mm) */
    double label_at[2], label_angle_deg, label_height; /* label position, direction, text height */
    double min_radius; /* smallest curvature radius of the centreline (mm; INFINITY if straight) */
    double max_half_width; /* largest h (mm) */
    bool self_intersecting; /* the outline crosses itself (checked exactly) */
} cs_cut_beam;

typedef struct cs_cut_layout {
    int64_t nbeams;
    cs_cut_beam *beams;
    double hole_diameter; /* mm */
    double width, height; /* extent of the sheet (mm), from 0 */
} cs_cut_layout;

/* Lay out the flat beams of f (out: free with cs_cut_free). CS_ERR_INVALID for options out of
 * range (the hole must be narrower than the widened beam). */
cs_status cs_cut_build(const cs_design_file *f, const cs_cut_def *def, cs_cut_layout *out, cs_error *err);
void cs_cut_free(cs_cut_layout *l);
/* True when the closed polygon (n points) has two non-adjacent edges that intersect. */
bool cs_cut_polygon_self_intersects(const double *xy, int64_t n);

/* Cut files, written atomically. SVG: mm document units, one group per family
 * (id/inkscape:label "family_A", "family_B": outlines as closed <path>, holes as <circle>) and
 * an "engrave" group of <text> labels; hairline strokes, no fill. DXF R12 (ASCII, $INSUNITS 4 =
 * mm): layers FAMILY_A, FAMILY_B (closed POLYLINEs and CIRCLEs) and ENGRAVE (TEXT). */
cs_status cs_cut_write_svg(const cs_cut_layout *l, const char *path, cs_error *err);
cs_status cs_cut_write_dxf(const cs_cut_layout *l, const char *path, cs_error *err);
/* Beam list: beam,label,family,length_mm,holes,xmin_mm,ymin_mm,xmax_mm,ymax_mm (one row per beam). */
cs_status cs_cut_write_csv(const cs_cut_layout *l, const char *path, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
