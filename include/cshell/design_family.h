/* cshell — forward exploration of C-shell layouts (thesis chapter 4): parametric topology
 * families, composable planar edits and the opening-angle distribution.
 *
 * Design note. A layout is the input of cs_design_def plus its design variables: planar node
 * positions, curves (node sequences; a closed curve repeats its first node at its end, as in
 * cshell.design/1, so that every curve of n entries has n − 1 segments; its cs_design_curve view
 * lists the node once and is closed), the curve family (0/1), and k perpendicular offsets per
 * segment (segments curve by curve, as in design.h). Lattice
 * layouts also carry a triangulation of their cells (CCW triangles over the nodes), the mesh
 * on which the harmonic map and Boundary First Flattening are computed.
 *
 * Edits (thesis §4.5, §4.6) act on a layout in order:
 *  - Möbius transform: inverse stereographic projection onto a sphere, rotation of the sphere
 *    about the in-plane axes x then y, stereographic projection back (conformal);
 *  - harmonic map onto a polygon (Eck et al. 1995 cotangent weights, or Floater 2003 mean value
 *    coordinates), boundary nodes placed on the polygon by arc length;
 *  - Boundary First Flattening (Sawhney & Crane 2017) with a target boundary scale u_B or a
 *    target boundary curvature κ̃ (turning angle per boundary node, sum 2π);
 *  - Gaussian RBF points: x += s exp(-r²/σ²) (x - c)/r (s > 0 repels, s < 0 attracts);
 *  - topology: drop segments with chord longer than a threshold, remove listed nodes; both
 *    then prune valence-1 nodes iteratively and merge nodes left inside a single curve.
 * Every map also remaps the offsets: each segment's sampled rest curve (cs_design_sample) is
 * mapped and the new offsets read off it at the chord fractions. Pointwise maps (Möbius, RBF)
 * map the samples exactly; mesh maps (harmonic, BFF) carry them by the piecewise-linear map of
 * the triangle beside the segment (segments must be mesh edges, else their offsets are kept). */
#ifndef CSHELL_DESIGN_FAMILY_H
#define CSHELL_DESIGN_FAMILY_H

#include "cshell/base.h"
#include "cshell/design.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A layout (all arrays owned; free with cs_layout_free). */
typedef struct cs_layout {
    int64_t nnodes;
    double *xy;               /* 2 nnodes (m) */
    int64_t ncurves;
    int64_t *curve_start;     /* ncurves + 1: curve c has nodes curve_nodes[curve_start[c] ..) */
    int64_t *curve_nodes;
    int *family;              /* ncurves: 0 or 1 */
    int64_t control_points;   /* k */
    double *offsets;          /* k nsegments (m) */
    int64_t ntris;            /* triangulated cells (0 = none) */
    int64_t *tris;            /* 3 ntris, CCW */
    cs_design_curve *curves;  /* ncurves views into curve_nodes, for cs_design_def */
} cs_layout;

/* Free the arrays and zero the layout. */
void cs_layout_free(cs_layout *L);
int64_t cs_layout_nsegments(const cs_layout *L);
/* base with nnodes, ncurves, curves, control_points set from L (valid while L lives). */
cs_design_def cs_layout_design_def(const cs_layout *L, const cs_design_def *base);
/* q = [xy | offsets] (2 nnodes + k nsegments entries). */
void cs_layout_q(const cs_layout *L, double *q);
/* Deep copy. */
cs_status cs_layout_copy(const cs_layout *src, cs_layout *dst, cs_error *err);

/* ---- Topology families (thesis §4.6) ---- */

/* Largest family layout: far beyond a built C-shell (the thesis' have about 150 joints), and
 * what a design file can go through (read back, its flat linkage checked) in about 30 s and
 * 1.5 GB. A family whose parameters give more nodes or segments is refused (CS_ERR_INVALID)
 * before anything is allocated. */
#define CS_LAYOUT_MAX_NODES 10000
#define CS_LAYOUT_MAX_SEGMENTS 20000

/* Rectangular lattice: nx × ny grid points (i dx, j dy), rotated by `rotation` (rad) about the
 * origin and shifted by origin. Rectangular cells: rows (family 0) and columns (family 1).
 * Rhombic cells: joints at the grid points with i + j even, curves along the two diagonals
 * (family 0 along +x+y, family 1 along +x-y); corner points on a single diagonal are free ends. */
typedef struct cs_lattice_def {
    int64_t nx, ny;         /* grid points, >= 2 each; default 6 × 6 */
    double dx, dy;          /* spacing (m), default 1 */
    double rotation;        /* rad, default 0 */
    double origin[2];       /* default 0 */
    bool rhombic;           /* default false */
    int64_t control_points; /* k, default 1 (offsets 0) */
} cs_lattice_def;
cs_lattice_def cs_lattice_def_default(void);
cs_status cs_layout_lattice(const cs_lattice_def *def, cs_layout *out, cs_error *err);

/* Annulus in polar coordinates: the lattice on θ ∈ [0, 2π) × r ∈ [r_inner, r_outer] with the
 * θ = 0 and θ = 2π sides identified (nangular joints per ring, nrings rings).
 * Rectangular cells: rings (family 0, closed around) and radial curves (family 1). With closed,
 * every ring is a closed curve of nangular segments (thesis §3.8's rings, periodic splines, no
 * seam); else each ring is cut at its seam, between the joints at θ = 2π(nangular-1)/nangular and θ = 0: with
 * seam_stub = 0 the seam segment is left out; with 0 < seam_stub < 0.5 two free ends are added,
 * at that fraction of the seam arc from each joint. Rhombic cells: joints at (m, i) with m + i
 * even (nangular even), both families spirals from the inner to the outer ring (open, no seam).
 * Offsets (k = control_points) make every segment follow its polar image (the arc r = const
 * or the spiral), read at the chord fractions. */
typedef struct cs_annulus_def {
    int64_t nangular;       /* default 12 (>= 3; even when rhombic) */
    int64_t nrings;         /* default 4 (>= 2) */
    double r_inner, r_outer; /* default 1, 2 */
    bool rhombic;           /* default false */
    double seam_stub;       /* default 0.25 (rings cut at the seam only) */
    int64_t control_points; /* default 1 */
    bool closed;            /* non-rhombic: closed rings (M segments each, no seam, periodic splines)
                               instead of rings cut at the seam; default false */
} cs_annulus_def;
cs_annulus_def cs_annulus_def_default(void);
cs_status cs_layout_annulus(const cs_annulus_def *def, cs_layout *out, cs_error *err);

/* Ring layout: one curve r(s) = r_inner + s (r_outer - r_inner), θ(s) (s ∈ [0, 1], θ strictly
 * increasing) copied ncopies times about the origin (family 0: θ_k = 2πk/n + θ(s) - θ(0)),
 * crossed by the copies of its mirror image (family 1: 2πl/n - θ(s) + θ(0)). Joints where they
 * cross: θ(s_m) - θ(0) = π m / n, m = 0 … floor(n (θ(1) - θ(0)) / π) (at least 1). Offsets
 * follow the curve at the chord fractions. */
typedef double (*cs_ring_curve_fn)(double s, void *ctx);
typedef struct cs_ring_def {
    int64_t ncopies;        /* default 8 */
    double r_inner, r_outer; /* default 1, 3 */
    cs_ring_curve_fn theta; /* NULL = θ(s) = twist s */
    void *ctx;
    double twist;           /* used when theta is NULL, rad; default π/2 */
    int64_t control_points; /* default 1 */
} cs_ring_def;
cs_ring_def cs_ring_def_default(void);
cs_status cs_layout_ring(const cs_ring_def *def, cs_layout *out, cs_error *err);

/* ---- Planar maps on points (thesis §4.5) ---- */

typedef struct cs_mobius_def {
    double centre[2]; /* sphere centre in the plane, default 0 */
    double height;    /* sphere centre height above the plane, default 0 */
    double radius;    /* default 1 (> 0) */
    double rot_x, rot_y; /* rotations about the x then y axis (rad), default 0 */
} cs_mobius_def;
cs_mobius_def cs_mobius_def_default(void);
/* out = M(in) for n points (may alias); CS_ERR_NUMERIC when a point maps to infinity. */
cs_status cs_mobius_map(const cs_mobius_def *def, int64_t n, const double *in, double *out, cs_error *err);

typedef struct cs_rbf_point {
    double centre[2];
    double strength; /* s (m): > 0 repels, < 0 attracts */
    double extent;   /* σ (m) > 0 */
} cs_rbf_point;
/* out = in + Σ_p s_p exp(-r²/σ_p²) (in - c_p)/r (r = |in - c_p|, no term at r = 0). */
void cs_rbf_map(int64_t npoints, const cs_rbf_point *pts, int64_t n, const double *in, double *out);

typedef enum cs_harmonic_weights { CS_HARMONIC_COTAN = 0, CS_HARMONIC_MEAN_VALUE = 1 } cs_harmonic_weights;
/* Harmonic map of a triangulated disk (nv vertices xy, ntri CCW triangles) onto the CCW
 * polygon poly (npoly vertices): boundary vertices by arc length, the boundary vertex nearest
 * to poly[0] placed on poly[0]; interior by the Laplace solve (cotangent: CHOLMOD; mean value:
 * not symmetric, dense LU, at most 3000 interior vertices). Vertices on no triangle are copied. */
cs_status cs_harmonic_map(int64_t nv, const double *xy, int64_t ntri, const int64_t *tri, int64_t npoly,
                          const double *poly, cs_harmonic_weights w, double *out, cs_error *err);

typedef enum cs_bff_target { CS_BFF_SCALE = 0, CS_BFF_CURVATURE = 1 } cs_bff_target;
/* Boundary First Flattening of a planar triangulated disk. target CS_BFF_SCALE: value[v] is
 * the log scale factor u at boundary vertex v (nv entries, only boundary ones read);
 * CS_BFF_CURVATURE: value[v] the target turning angle κ̃ at boundary vertex v (sum 2π).
 * value NULL = u_B = 0 (scale) / a disk (κ̃ proportional to the dual boundary length).
 * The result is placed with the centroid and the direction of the first boundary edge of the
 * input (rigid placement). */
cs_status cs_bff_map(int64_t nv, const double *xy, int64_t ntri, const int64_t *tri, cs_bff_target target,
                     const double *value, double *out, cs_error *err);
/* A uv chart of a triangulated disk in space (nv vertices x, 3 coordinates each) onto the unit
 * square: the boundary split at its four corners (the boundary vertices extreme along −x−y, x−y,
 * x+y, −x+y, in the loop's order; quarters of the arc length when they are not distinct), each
 * piece by arc length onto a side, the interior by the harmonic extension with cotangent weights
 * clamped positive (a convex-combination map: one-to-one, Floater 2003); the triangles keep
 * their orientation (the boundary loop runs counter-clockwise in uv). uv: 2 nv entries. */
cs_status cs_mesh_square_chart(int64_t nv, const double *x, int64_t ntri, const int64_t *tri, double *uv, cs_error *err);
/* Boundary loop of a triangulated disk (CCW), written to loop (nv entries); returns its length,
 * -1 when the boundary is not one loop, -2 when out of memory. */
int64_t cs_mesh_boundary_loop(int64_t nv, int64_t ntri, const int64_t *tri, int64_t *loop);

/* ---- Edits ---- */

typedef enum cs_edit_kind {
    CS_EDIT_MOBIUS, CS_EDIT_HARMONIC, CS_EDIT_BFF, CS_EDIT_RBF, CS_EDIT_DROP_LONG, CS_EDIT_REMOVE_NODES
} cs_edit_kind;
/* One edit with its parameters resolved against the layout (radians, sphere placed, per-node
 * BFF targets): what the maps take. The edit language (include/cshell/design_edit.h: cs_edit,
 * parsed from and formatted to "KIND:key=value,...") resolves to it in cs_edit_apply. */
typedef struct cs_layout_edit {
    cs_edit_kind kind;
    cs_mobius_def mobius;
    int64_t npoly; const double *poly; cs_harmonic_weights weights; /* harmonic */
    cs_bff_target bff_target; const double *bff_value;              /* BFF (nnodes entries or NULL) */
    int64_t nrbf; const cs_rbf_point *rbf;                          /* RBF */
    double max_length;                                              /* drop long (chord, m) */
    int64_t nremove; const int64_t *remove;                         /* remove nodes */
} cs_layout_edit;
/* Apply the edits in order (in/out layout). Node indices change with topology edits (nodes
 * renumbered in order, the triangulation dropped). A point map (Möbius, RBF, harmonic, BFF) that
 * turns over or collapses a cell of the triangulation fails with CS_ERR_INVALID, naming the
 * cell (the layout is then left as that map made it). */
cs_status cs_layout_apply_edits(cs_layout *L, int64_t nedits, const cs_layout_edit *edits, cs_error *err);
/* Topology edits by themselves (see the note at the top). */
cs_status cs_layout_drop_long(cs_layout *L, double max_length, cs_error *err);
cs_status cs_layout_remove_nodes(cs_layout *L, int64_t n, const int64_t *nodes, cs_error *err);

/* ---- Opening angles (thesis §4.4) ---- */
typedef struct cs_angle_stats {
    int64_t njoints;
    double min, max, range, mean;
    int64_t nbins;    /* histogram of [0, π) in nbins equal bins */
    int64_t *hist;    /* owned; free with cs_angle_stats_free */
    double *angles;   /* njoints, in node order of the joints (rad, in (0, π)) */
} cs_angle_stats;
/* Opening angle at every joint: the angle from the tangent of the joint's first curve to that of
 * its second (curve order), counter-clockwise, in [0, π), tangents of the design's rest splines
 * (opt: design options, NULL = defaults with oversample 8; second-order one-sided differences of
 * the sampled rest polylines). */
cs_status cs_layout_opening_angles(const cs_layout *L, const cs_design_def *opt, int64_t nbins,
                                   cs_angle_stats *out, cs_error *err);
void cs_angle_stats_free(cs_angle_stats *s);


/* ---- Polar-rectangle edits of the annulus and composition by cutting (src/design/compose.c) ---- */

/* Edits of the polar rectangle (thesis §4.6, Figure 4.5): the annulus lattice lives on the
 * rectangle (θ, ρ) ∈ [0, 2π) × [0, 1] (ρ = (r - r_inner)/(r_outer - r_inner) of cs_annulus_def)
 * with θ = 0 and θ = 2π identified. The edits map the rectangle to itself in order, then
 * (θ, ρ) → r(ρ) (cos θ, sin θ) with r(ρ) = r_inner + (r_outer - r_inner) ρ. Every edit commutes
 * with θ ↦ θ + 2π (the seam stays consistent: Φ(θ + 2π, ρ) = Φ(θ, ρ) + (2π, 0)):
 *  - CS_POLAR_RBF: (θ, ρ) += s Σ_{j=-2..2} exp(-d_j²/σ²) (Δθ + 2πj, Δρ)/d_j, Δθ = θ - θ_c wrapped
 *    to [-π, π), Δρ = ρ - ρ_c, d_j = |(Δθ + 2πj, Δρ)| (no term at d_j = 0): a Gaussian point in
 *    rectangle units (θ in rad, ρ in [0, 1]); s > 0 repels, s < 0 attracts. A point at ρ_c = 0
 *    (or 1) edits the inner (outer) ring independently of the other.
 *  - CS_POLAR_PROFILE: ρ ↦ sign(ρ) |ρ|^p: the radial profile r(ρ) = r_inner + (r_outer - r_inner) ρ^p
 *    (p = 1 linear; p > 1 rings crowd at the inner radius).
 *  - CS_POLAR_TWIST: θ ↦ θ + τ ρ (radial curves become spirals).
 * Segments follow the image of their straight segment in the rectangle (rings: ρ constant;
 * radial: θ constant; rhombic spirals: both linear), read into the offsets at the chord fractions. */
typedef enum cs_polar_edit_kind { CS_POLAR_RBF = 0, CS_POLAR_PROFILE = 1, CS_POLAR_TWIST = 2 } cs_polar_edit_kind;
typedef struct cs_polar_edit {
    cs_polar_edit_kind kind;
    double theta, rho;  /* RBF centre (rad, 1) */
    double strength;    /* RBF s (rectangle units) */
    double extent;      /* RBF σ > 0 (rectangle units) */
    double power;       /* profile p > 0 */
    double tau;         /* twist τ (rad) */
} cs_polar_edit;
/* Rectangle points in (θ, ρ pairs, n of them) → out (may alias): the edits in order. */
void cs_polar_map(int64_t nedits, const cs_polar_edit *edits, int64_t n, const double *in, double *out);
/* The annulus of def with the polar edits applied (nedits = 0: cs_layout_annulus up to round-off).
 * CS_ERR_INVALID for a non-finite edit, extent <= 0, power <= 0, a point mapped to r <= 0, or a
 * fold (the Jacobian of the rectangle map not positive at a node or a sampled segment point). */
cs_status cs_layout_annulus_polar(const cs_annulus_def *def, int64_t nedits, const cs_polar_edit *edits,
                                  cs_layout *out, cs_error *err);

/* Composition by cutting and reconnecting (thesis §3.6, "composed by cutting and reconnecting
 * their boundary curves", Figure 3.3). The cut line passes through `point` along `direction`;
 * A keeps its part on the left of the line (n·(x - point) >= -tol, n = ẑ × direction / |direction|),
 * B its part on the right (<= tol). Nodes within tol of the line are on it.
 *  1. Cut: a segment is kept when both its nodes are on the kept side (segments crossing the
 *     line are dropped, not split); a curve falls apart into its runs of kept segments.
 *  2. Seam: each on-line node of B within tol of an on-line node of A is merged into it (A's
 *     position). A segment of B whose two nodes merge into the two nodes of a segment of A
 *     (a boundary curve along the cut in both) is dropped: A's copy is kept.
 *  3. Reconnect (join = true): at a merged node, a curve of A ending there and a curve of B
 *     ending there of the same family are continued into one curve (offsets kept; a reversed
 *     run has its offsets reversed and negated). Ends left unpaired stay free ends or joints.
 *  4. A node left inside a single curve (no crossing curve any more) is merged into the
 *     segment through it (offsets refitted on the joined control polygons); nodes on no kept
 *     segment are dropped.
 * Rejected (CS_ERR_INVALID, a message naming the position): different k; no merged node (the
 * parts do not meet on the cut); two B nodes merging into one A node; an on-line node of one
 * part inside an on-line segment chord of the other (spacings that do not match along a shared
 * boundary curve); a chord of A crossing a chord of B; a node on three or more curves; a
 * join that would close a curve into a loop or nothing left. The output has no triangulation
 * (ntris = 0); nodes are A's kept nodes in order, then B's unmerged kept nodes. Joints are
 * the nodes on two curves. Curvature (offsets) across the cut is not smoothed. */
typedef struct cs_compose_def {
    double point[2];     /* default 0 */
    double direction[2]; /* default (0, 1): A keeps x <= point.x, B keeps x >= point.x */
    double tol;          /* m, default 1e-6 */
    bool join;           /* default true */
} cs_compose_def;
cs_compose_def cs_compose_def_default(void);
/* The layout of design d at q (nodes, curves, offsets; family: ncurves entries or NULL = 0;
 * no triangulation), e.g. of a loaded cshell.design/1 file for cs_layout_compose. */
cs_status cs_layout_from_design(const cs_design *d, const double *q, const int *family, cs_layout *out, cs_error *err);
cs_status cs_layout_compose(const cs_layout *A, const cs_layout *B, const cs_compose_def *def, cs_layout *out,
                            cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
