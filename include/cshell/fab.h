/* cshell — fabrication: cut files of a C-shell's flat beams (laser-cut files: SVG, DXF R12,
 * beam list CSV; thesis §3.8).
 *
 * Design note. Every curve is one beam, cut flat. Its centreline is the sampled rest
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
#ifndef CSHELL_FAB_H
#define CSHELL_FAB_H

#include "cshell/base.h"
#include "cshell/design.h"

#ifdef __cplusplus
extern "C" {
#endif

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

/* The flat beams to cut: one per curve of a design (arrays borrowed). From a design file:
 * cs_design_file_def, cs_design_file_q, cs_design_file_families, cs_design_file_beam_width. */
typedef struct cs_cut_source {
    const cs_design_def *design; /* topology and spline options (the layout samples it more finely) */
    const double *q;             /* design variables (cs_design_nvars entries) */
    const int *family;           /* family of every curve (0 = A, 1 = B) */
    double beam_width;           /* in-plane beam width (m) */
} cs_cut_source;

/* Largest widening, in beam widths. */
#define CS_CUT_MAX_WIDEN 10
/* Most outline points of one beam (the exact self-intersection test compares its edges pairwise,
 * by chunks) and of a whole layout: about 125 m of beam, and 2.5 km, at 0.5 mm steps. */
#define CS_CUT_MAX_BEAM_POINTS 500000
#define CS_CUT_MAX_POINTS 10000000

/* Check def for beams of width beam_width (m): hole_diameter >= 0 and below the widened width,
 * 0 <= widen <= CS_CUT_MAX_WIDEN beam widths, max_step > 0, sheet_width > 0, 0 <= gap <=
 * sheet_width. CS_ERR_INVALID with *field (may be NULL) the name of the member out of range. */
cs_status cs_cut_def_check(const cs_cut_def *def, double beam_width, const char **field, cs_error *err);
/* Lay out the flat beams of src (out: free with cs_cut_free). CS_ERR_INVALID for options out of
 * range (cs_cut_def_check) and for beams that need more than CS_CUT_MAX_BEAM_POINTS outline points
 * (CS_CUT_MAX_POINTS in all). */
cs_status cs_cut_build(const cs_cut_source *src, const cs_cut_def *def, cs_cut_layout *out, cs_error *err);
void cs_cut_free(cs_cut_layout *l);
/* True when the closed polygon (n points) has two non-adjacent edges that intersect (also when out
 * of memory: it cannot tell). */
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
