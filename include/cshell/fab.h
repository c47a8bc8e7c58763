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
 * intersection test: self_intersecting); when it does, near_distance tells whether the cause is
 * not the curvature but two stretches of the beam (often its two ends) closer than a beam width.
 *
 * Rings. A closed curve (its first node repeated at its end, cshell.design/1) is one beam too,
 * an annulus-like strip: its centreline is the periodic rest curve sampled around once (ending on
 * its first point), offset both ways by h(s) as above, the widening wrapping around (the first
 * joint's neighbours are the last and the second), with no caps. The two sides are two loops:
 * outline the outer one (counter-clockwise), inner the one inside it (clockwise); each loop and
 * the two against each other are checked for crossings (self_intersecting), near_distance takes
 * the shorter way around, and area is the outer loop's less the inner's (2 h L at a constant
 * half width). Holes, labels and joint arc lengths as for open beams, from the ring's first node.
 * The boxes packing uses the outer loop's bounding box (the hole unused); the shapes nesting the
 * strip between the loops, so that other beams (smaller rings too) nest in a ring's hole, the gap
 * from its inner loop.
 *
 * Names. Beams are numbered per family from 1 in curve order (A1, A2, …, B1, …). Every joint
 * hole carries the joint's ID: the linkage joint index (the joint numbering of `cshell deploy`
 * and of cs_design_node_joint), the same on the two beams that meet there; it is engraved next to
 * the hole. Labels are outlines, never live text: SVG labels are cairo's glyph outlines (filled
 * paths), DXF labels a built-in single-stroke font (open polylines; docs/formats.md).
 *
 * Packing. Each beam is first turned end to end horizontal (a ring stays as it lies), and its
 * smallest bounding rectangle that fits the usable bed (the sheet less a margin of gap on every
 * side) is found (1 degree steps); the beams are placed largest first (longest box, then largest
 * box area), each on the first sheet where it fits, a new sheet when none. A sheet_height of 0
 * is a single sheet of unbounded height (a strip of sheet_width). A beam that fits in no
 * orientation is an error naming it. One stock plate per sheet: the beams are grouped by their
 * sheet thickness (cs_cut_beam thickness, exactly equal values in mm; 0, not stated, is a group
 * too), each group packed as above on sheets (or a strip) of its own, the groups' sheets one
 * after the other, thinnest first; a layout of one thickness is packed as if ungrouped. Two packings:
 *  - shapes (the default): true-shape nesting, bottom-left fill of the outlines themselves, each
 *    tried at quarter turns of its end to end position and of its smallest box (up to 8 turns);
 *    the turn and position kept is the one with the lowest top edge, then the leftmost. The
 *    search runs on an occupancy raster of the sheet (1 mm cells, larger on beds over a square
 *    metre): the placed outlines' cells, against the candidate's cells grown by the gap plus two
 *    cells, so that a free position is at least the gap from every placed outline whatever the
 *    sampling; then the beam slides down, left and down again as far as the exact clearance test
 *    (every edge pair within the gap, and neither outline inside the other's material: a ring's
 *    hole is free) allows. Curved beams then nest into each other's bends, where their boxes
 *    would not, and into rings.
 *  - boxes: the rectangles, grown by gap, packed by MaxRects (Jylänki 2010, "A thousand ways to
 *    pack the bin", bottom-left rule, 90 degree turns allowed).
 *
 * Coordinates. One convention in every file: millimetres, x to the right, y up, origin at the
 * sheet's lower left corner (DXF natively, the beam CSV, and the SVG through one y-flipping
 * group, so that the numbers in the three files are the same). The assembly sheet and list use
 * the design's flat coordinates in millimetres (x right, y up).
 *
 * Units of a layout: millimetres. */
#ifndef CSHELL_FAB_H
#define CSHELL_FAB_H

#include "cshell/base.h"
#include "cshell/design.h"
#include "cshell/kit.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How the beams are laid on the sheets (design note above). */
typedef enum cs_cut_packing {
    CS_CUT_PACK_SHAPES = 0, /* true-shape nesting of the outlines */
    CS_CUT_PACK_BOXES = 1   /* MaxRects packing of their bounding rectangles */
} cs_cut_packing;

typedef struct cs_cut_def {
    double hole_diameter; /* joint hole diameter (mm), default 3; 0 = no holes; < beam width */
    double widen;         /* extra beam width at the joints (mm), default 0 */
    bool square_ends;     /* square caps instead of round ones; default false */
    double max_step;      /* longest centreline step (mm), default 0.5 */
    double sheet_width;   /* sheet (bed) width (mm), default 600 */
    double sheet_height;  /* sheet (bed) height (mm); default 0 = one sheet of unbounded height (per thickness) */
    double gap;           /* spacing between packed beams and margin along the sheet edges (mm), default 5 */
    bool joint_labels;    /* engrave every hole's joint ID next to it; default true */
    cs_cut_packing packing; /* default CS_CUT_PACK_SHAPES */
} cs_cut_def;

cs_cut_def cs_cut_def_default(void);

/* A label to engrave (sheet coordinates, mm). */
typedef struct cs_cut_label {
    char text[24];    /* capitals, digits and '-' */
    double at[2];     /* centre of the text */
    double angle_deg; /* reading direction, folded into (-90, 90] so that it reads left to right */
    double height;    /* cap height */
} cs_cut_label;

/* One beam (one curve), in sheet coordinates (mm). */
typedef struct cs_cut_beam {
    int64_t curve;     /* curve index */
    int family;        /* 0 = A, 1 = B */
    int64_t number;    /* 1, 2, … within its family, in curve order */
    char label[24];    /* "A3": family letter and number */
    int64_t sheet;     /* sheet it is packed on (0-based) */
    int64_t npoints;   /* outline vertices (closed polygon, closing edge implicit, CCW; a ring's outer loop) */
    double *outline;   /* 2 npoints */
    int64_t nholes;    /* holes: njoints, or 0 without holes */
    double *holes;     /* 2 nholes: hole centres */
    int64_t njoints;   /* joints on the curve, in order along it */
    int64_t *joint_id; /* njoints linkage joint indices */
    double *joint_s;   /* njoints arc lengths from the beam's start (mm) */
    double *joint_flat; /* 2 njoints: joint positions in the flat design (mm) */
    int64_t ncenter;   /* centreline points */
    double *center;    /* 2 ncenter: centreline in the flat design (mm) */
    double to_sheet[6]; /* flat design -> sheet: x' = a x + b y + c, y' = d x + e y + f */
    int64_t nlabels;   /* engraved labels: the beam's name first, then one per hole (joint ID) */
    cs_cut_label *labels;
    double area;       /* area inside the outline, less the inner loop's of a ring (mm^2) */
    double length;     /* centreline arc length (mm) */
    double bbox[4];    /* outline bounding box: x min, y min, x max, y max (mm) */
    double label_at[2], label_angle_deg, label_height; /* label position, direction, text height */
    double min_radius; /* smallest curvature radius of the centreline (mm; INFINITY if straight) */
    double max_half_width; /* largest h (mm) */
    bool self_intersecting; /* the outline crosses itself (checked exactly) */
    /* The closest approach of the centreline to itself between points more than 2 pi max_half_width
     * apart along it (mm; INFINITY if none): below twice the half width, two stretches of the beam
     * overlap (the outline crosses itself whatever the curvature), at arc lengths near_s. */
    double near_distance, near_s[2];
    /* A closed curve (a ring, design note above): no ends, outline is the outer loop and inner the
     * loop inside it (members appended last, so that the layout of the ones above stays). */
    bool closed;       /* the curve is closed */
    int64_t ninner;    /* inner loop vertices (closed polygon, closing edge implicit, clockwise); 0 if open */
    double *inner;     /* 2 ninner */
    /* The thickness of the sheet it is cut from (mm; 0: not stated, as for a design's beams). A kit
     * piece's (cs_cut_build_pieces); only beams of one thickness share a sheet (design note,
     * Packing), whose cut files state it. */
    double thickness;
} cs_cut_beam;

typedef struct cs_cut_layout {
    int64_t nbeams;
    cs_cut_beam *beams;
    double hole_diameter; /* mm */
    double width, height; /* extent of every sheet (mm), from 0: the bed, or the used strip when unbounded (the
                           * widest and longest, with strips of several sheet thicknesses) */
    int64_t nsheets;
    double *sheet_area;   /* nsheets: area of the beams' outlines on each sheet (mm^2) */
    double *sheet_thickness; /* nsheets: the thickness of every beam on each sheet (mm; 0: not stated) */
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
 * 0 <= widen <= CS_CUT_MAX_WIDEN beam widths, max_step > 0, sheet_width > 0, sheet_height >= 0,
 * 0 <= gap <= sheet_width, a known packing. CS_ERR_INVALID with *field (may be NULL) the name of the member out of range. */
cs_status cs_cut_def_check(const cs_cut_def *def, double beam_width, const char **field, cs_error *err);
/* Lay out the flat beams of src (out: free with cs_cut_free; its beams state no sheet thickness).
 * CS_ERR_INVALID for options out of range (cs_cut_def_check), for beams that need more than
 * CS_CUT_MAX_BEAM_POINTS outline points (CS_CUT_MAX_POINTS in all) and for a beam that fits the
 * sheet in no orientation (named). A closed curve gives a ring of two loops (design note above). */
cs_status cs_cut_build(const cs_cut_source *src, const cs_cut_def *def, cs_cut_layout *out, cs_error *err);
void cs_cut_free(cs_cut_layout *l);
/* True when the closed polygon (n points) has two non-adjacent edges that intersect (also when out
 * of memory: it cannot tell). */
bool cs_cut_polygon_self_intersects(const double *xy, int64_t n);

/* How the cut files look: colours ("#rrggbb") of the cut lines (outlines, holes), the engraved
 * labels and the score lines (centrelines, when score_centerlines), the cut hairline and a
 * preview stroke width that browsers use (an SVG `@media screen` rule; 0: none). */
typedef struct cs_cut_style {
    char cut[8], engrave[8], score[8];
    double hairline;       /* mm, default 0.025 */
    double preview_width;  /* mm, default 0.3 */
    bool score_centerlines; /* default false */
} cs_cut_style;

cs_cut_style cs_cut_style_default(void);
/* Set colours from "cut=#ff0000,engrave=#0000ff,score=#00a000" (any subset). CS_ERR_INVALID with
 * a message naming the bad item. */
cs_status cs_cut_style_parse_colors(cs_cut_style *s, const char *text, cs_error *err);
/* AutoCAD colour index (1-7) nearest to a "#rrggbb" colour (DXF R12 layers have no true colour). */
int cs_cut_dxf_colour(const char *hex);

/* Cut files of one sheet (0-based), written atomically, in the style s (NULL: the default). SVG:
 * mm document units, the sheet's size, one y-flipping group (the layout's coordinates, y up)
 * holding the layers (inkscape groupmode layer) "cut" (one <g id="beam_A1"> per beam: closed
 * <path id="outline_A1">, a ring's <path id="inner_A1"> after it, <circle id="joint_12_A1">
 * holes), "engrave" (filled glyph outline paths, no <text>) and "score" (centreline paths). DXF
 * R12 (ASCII, $INSUNITS 4 = mm): layers CUT (closed POLYLINEs: one per beam, a ring's inner loop
 * a second; CIRCLEs), ENGRAVE (single-stroke open POLYLINEs), SCORE. When the sheet states a
 * thickness (sheet_thickness > 0, that of all its beams), the SVG has <desc id="sheet_thickness">
 * and the DXF a TEXT entity on a layer NOTE (neither cut nor engraved), above the sheet's top edge:
 * "sheet thickness 3 mm". CS_ERR_INVALID, writing nothing, for a sheet whose beams' thicknesses
 * differ from each other or from its sheet_thickness (one stock plate per sheet: the packing never
 * makes one; without sheet_thickness, NULL, the beams' own). */
cs_status cs_cut_write_svg_sheet(const cs_cut_layout *l, int64_t sheet, const cs_cut_style *s, const char *path,
                                 cs_error *err);
cs_status cs_cut_write_dxf_sheet(const cs_cut_layout *l, int64_t sheet, const cs_cut_style *s, const char *path,
                                 cs_error *err);
/* The first sheet in the default style (layouts of one sheet, as cshell optimize writes). */
cs_status cs_cut_write_svg(const cs_cut_layout *l, const char *path, cs_error *err);
cs_status cs_cut_write_dxf(const cs_cut_layout *l, const char *path, cs_error *err);
/* Beam list: beam,label,family,sheet,length_mm,holes,xmin_mm,ymin_mm,xmax_mm,ymax_mm (one row per
 * beam; sheet from 1; bounding box in sheet coordinates). */
cs_status cs_cut_write_csv(const cs_cut_layout *l, const char *path, cs_error *err);
/* Assembly list: beam,label,family,hole,joint,s_mm,x_mm,y_mm (one row per joint of every beam, in
 * order along it; s from the beam's start, x y in the flat design). */
cs_status cs_cut_write_assembly_list(const cs_cut_layout *l, const char *path, cs_error *err);

/* Mean opening angle of the flat layout (rad): at every joint, the angle from the A beam's tangent
 * to the B beam's, in (0, pi), as the linkage measures it (cshell/linkage.h). NAN without joints. */
double cs_cut_mean_opening_angle(const cs_cut_layout *l);

/* Assembly sheet of the flat layout (SVG or PDF through cairo, by the .svg / .pdf name, written
 * atomically): every beam's centreline and name, every joint's ID, and at every joint an arc
 * between its two beams with arrows that open it (target_angle, rad, above the mean flat opening
 * angle) or close it (below); no arrows when target_angle is NAN.
 * Glyphs are outlines in both formats. CS_ERR_INVALID for another file name. */
cs_status cs_cut_write_assembly(const cs_cut_layout *l, double target_angle, const char *path, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Cut pieces of a kit of parts (thesis chapter 5; docs/kit.md "Cut pieces and assembly lists").
 *
 * Design note. A rationalized C-shell (cshell/kit.h) is built from straight beams and rigid
 * corners. A piece is one straight bar of the beam width cut from a linear or an end part; the
 * corners are the angular parts, rigid connectors (brackets) of a fixed angle that join two bars'
 * ends, which the kit does not dimension and so are not cut here (they are counted).
 *  - linear part (a, b), a <= b: a bar of length a + b from one corner to the next, the joint hole
 *    on its centreline at a from its start end. A mirrored use (b, a) along the rod is the same bar
 *    turned end for end, so one piece serves both uses.
 *  - end part (l): the rod ends at its joint (a boundary element of thesis §5.6, one corner). The
 *    bar runs from the corner over l to the joint and on past it by half the beam width, so that
 *    the hole (at half a width from its start end) is enclosed as the layout's beam ends enclose
 *    theirs: length l + w/2.
 * Bars end square at their corners (the corner is the point where two bars' centrelines meet;
 * the connector holds both ends) and at a free rod end (which counts as a linear part's far end).
 * The outline is the layout's own (cs_cut_build with square ends, the widening around the hole
 * included), packed by the same packing and written by the same writers: the piece's name on the
 * sheets (the SVG ids) is its part's name and its copy ("L3-2"); engraved are the piece's
 * hole_label, when it has one, beside the hole on the longer side and the part's name ("L3") in the
 * middle of what that side leaves (of the other side when too little is left).
 * The piece's own frame (its "flat" coordinates: centre and joint_flat of cs_cut_beam, to_sheet)
 * has x along the bar from its start end, y across: the hole at (a, 0) or (w/2, 0).
 *
 * Copies (cs_cut_copies). With CS_CUT_COPIES_ALL (what a workshop building every design needs)
 * every use of a part in every design is one piece, tied to that use: its design and joint, the
 * hole labelled with the joint ID (with several designs "D-J": the design from 1, the joint ID).
 * With CS_CUT_COPIES_REUSE the designs are built one after another from the same pieces (thesis
 * §5.8 "Part Reuse"): a part has as many pieces as the design that uses it most, not tied to a
 * joint (no hole label), the k-th use of the part in a design (in element order) taking piece k.
 *
 * Sheet thickness. A piece is cut from a sheet as thick as its design's beam across the cut (a
 * C-shell's section height on the joint normal, a grid lamella's thickness): a piece tied to a use
 * has its design's, a reused piece the thickest of the designs that use its part (as its width).
 * Pieces of different thicknesses are laid out on different sheets (design note above, Packing:
 * thinnest first), each sheet's cut files stating its thickness (cs_cut_write_svg_sheet,
 * cs_cut_write_dxf_sheet); a kit of designs of one thickness is laid out as without them. */

/* How many pieces to cut (design note above). */
typedef enum cs_cut_copies {
    CS_CUT_COPIES_ALL = 0,  /* one piece per use over all designs (default) */
    CS_CUT_COPIES_REUSE = 1 /* per part, the most uses of one design */
} cs_cut_copies;

/* One straight piece to cut (mm). */
typedef struct cs_cut_piece {
    cs_kit_kind kind;      /* CS_KIT_LINEAR or CS_KIT_END */
    int64_t part;          /* part index within its kind (from 0) */
    int64_t copy;          /* 1, 2, ... among its part's pieces */
    int64_t design;        /* design of the use it is tied to (from 0), or -1 */
    int64_t joint;         /* joint ID of that use, or -1 */
    char hole_label[24];   /* engraved beside the hole ("": none); capitals, digits and '-' */
    double lengths[2];     /* linear: a (start end to hole), b (hole to far end); end: [0] the part's length, [1] 0 */
    double width;          /* bar width (mm), > 0 */
    double thickness;      /* thickness of the sheet it is cut from (mm), >= 0 (0: not stated) */
} cs_cut_piece;

/* The kit's uses (the designs' elements on their parts), as cs_cut_kit_pieces reads them. */
typedef struct cs_cut_kit {
    int64_t ndesigns;
    const int64_t *el0, *nel;     /* design k's elements are el[el0[k] .. el0[k] + nel[k]) */
    const cs_kit_element *el;     /* every design's elements (cs_kit_rational_elements, concatenated) */
    const int64_t *assign;        /* part of every element within its kind (cs_kit_projection_assignment) */
    int64_t nparts[CS_KIT_NKINDS];
    const double *linear, *end;   /* part values (m): 2 per linear part (sorted), 1 per end part */
    const double *width;          /* beam width of every design (m) */
    const double *thickness;      /* sheet thickness of every design (m, > 0), or NULL: not stated */
} cs_cut_kit;

/* Name of part `part` of a kind: "L1", "L2", ... (linear), "E1", ... (end), "C1", ... (angular
 * corners), written to buf (n >= 24). */
void cs_cut_part_name(cs_kit_kind kind, int64_t part, char *buf, size_t n);
/* Cut length of a piece and its hole's distance from its start end (mm; design note). */
void cs_cut_piece_geometry(const cs_cut_piece *p, double *length, double *hole);
/* The pieces to cut for the kit's uses (*pieces: *npieces of them, cs_free it), linear parts first
 * then end parts, each part's pieces in copy order, and the piece of every element (piece_of: as
 * many entries as elements, -1 for angular elements). CS_ERR_INVALID for a part out of range or a
 * bad width. */
cs_status cs_cut_kit_pieces(const cs_cut_kit *kit, cs_cut_copies copies, cs_cut_piece **pieces, int64_t *npieces,
                            int64_t *piece_of, cs_error *err);
/* Lay out the pieces (out: free with cs_cut_free; beam b is piece b, its curve field the piece
 * index, family 0 for linear and 1 for end pieces) with def's hole diameter, widening, step,
 * sheets, gap, labels and packing (its square_ends is ignored: pieces end square). CS_ERR_INVALID
 * for def out of range for the narrowest piece (cs_cut_def_check), a piece not longer than its
 * width, or one that fits the sheet in no orientation (named). */
cs_status cs_cut_build_pieces(const cs_cut_piece *pieces, int64_t npieces, const cs_cut_def *def, cs_cut_layout *out,
                              cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
