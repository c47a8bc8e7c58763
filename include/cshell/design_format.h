/* cshell — design files ("cshell.design/1", docs/formats.md): reading and writing. The cut
 * files of a design's flat beams are in cshell/fab.h.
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
 * For design optimization (thesis §3.5) a file also holds per-node target weights (optional
 * "target_weights", default all 1; the thesis' Fig. 3.7 weights the boundary joints up) and the
 * beams' material may give a yield stress for the stress constraint. The parsed JSON is kept,
 * so that an optimized design is written back with only its nodes and offsets changed
 * (cs_design_file_format_q).
 *
 * Geometry is bounded relative to the design itself, with ℓ its median node spacing (over the
 * nodes, the chord of each one's shortest segment; robust to a few far nodes, or a far cluster
 * of them): every segment chord and every offset at most
 * CS_DESIGN_MAX_RATIO ℓ (a node pulled a million spacings away would make the cut layout
 * sample kilometres of beam at half-millimetre steps), and every coordinate within
 * CS_DESIGN_MAX_REACH ℓ of the origin (beyond it double precision no longer resolves a
 * segment to a millionth of its length). Errors name the node (nodes[i], when all its
 * segments are too long), the segment (curves[c][k]) or the offset (offsets[s][i]).
 */
#ifndef CSHELL_DESIGN_FORMAT_H
#define CSHELL_DESIGN_FORMAT_H

#include "cshell/base.h"
#include "cshell/design.h"
#include "cshell/linkage_format.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_DESIGN_FORMAT "cshell.design/1"
/* Largest segment chord and offset, in median node spacings (see the design note). */
#define CS_DESIGN_MAX_RATIO 1e3
/* Largest coordinate, in median node spacings. */
#define CS_DESIGN_MAX_REACH 1e9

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
/* The families of all curves (ncurves entries, owned by f). */
const int *cs_design_file_families(const cs_design_file *f);
/* The design's definition (topology and spline options; valid while f lives). */
const cs_design_def *cs_design_file_def(const cs_design_file *f);
/* In-plane beam width (m): the section outline's extent along u (d1); and its thickness along v. */
double cs_design_file_beam_width(const cs_design_file *f);
double cs_design_file_beam_thickness(const cs_design_file *f);
/* Per-node target weights of design optimization (nnodes entries, all 1 when the file gives
 * none; never NULL for a loaded file; the entries of free ends are not used). */
const double *cs_design_file_target_weights(const cs_design_file *f);
/* Whether node is a boundary joint of the grid: the first or last joint along at least one of
 * its two curves, free ends skipped (false for free ends and out-of-range nodes). */
bool cs_design_file_boundary_node(const cs_design_file *f, int64_t node);
/* The file's rotational symmetry ("symmetry", checked against the layout; owned by f), NULL when
 * it gives none: design optimization then varies only the base nodes and offsets. */
const cs_design_symmetry *cs_design_file_symmetry(const cs_design_file *f);
/* The beams' material's yield stress (Pa, its "yield_stress"), NAN when the file gives none. */
double cs_design_file_yield_stress(const cs_design_file *f);

/* The flat linkage of the design as a loaded linkage file (owned by the caller): the
 * equivalent cshell.linkage/1 file (joints in node order of the joint nodes, one rod per
 * curve with its free ends, rest polylines from the sampled curves, the same materials,
 * sections, actuation, pin and deployment). */
cs_linkage_file *cs_design_file_linkage(const cs_design_file *f, cs_error *err);

/* Deploy hook: load path as a linkage file; a cshell.design/1 file (its "format") becomes its
 * flat linkage, anything else is read by cs_linkage_file_parse. */
cs_linkage_file *cs_design_or_linkage_load(const char *path, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Writing */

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
    int64_t symmetry_rotations;       /* "symmetry": rotation order n >= 2 (0 = left out) */
    double symmetry_centre[2];        /* its centre (m); default 0, 0 */
} cs_design_write_def;

cs_design_write_def cs_design_write_def_default(void);
/* The cshell.design/1 text of d (cs_free() it; deterministic: the same d gives the same bytes). */
char *cs_design_file_format_text(const cs_design_write_def *d, cs_error *err);
/* Format d, check the text with the reader (its error when it does not load: the file is not
 * written) and write it atomically to path. */
cs_status cs_design_file_write(const cs_design_write_def *d, const char *path, cs_error *err);

/* The cshell.design/1 text (cs_free() it) of the loaded file f with new variables q
 * (cs_design_nvars entries, the layout of cs_design_file_q): "nodes" from the first 2 nnodes
 * entries, "offsets" from the rest, every other key of the file kept ("symmetry" only while q keeps
 * it, to 1e-9 of the layout's extent); numbers %.17g, so q
 * reads back bitwise. The text is parsed back: NULL with the reader's error when it does not
 * load (a degenerate q), CS_ERR_INVALID for a non-finite entry. */
char *cs_design_file_format_q(const cs_design_file *f, const double *q, cs_error *err);
/* cs_design_file_format_q, written atomically to path (nothing is written on an error). */
cs_status cs_design_file_write_q(const cs_design_file *f, const double *q, const char *path, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
