/* cshell — the edit language: edits of a layout (thesis §4.5, §4.6) written as text, as
 * `cshell generate --edit` takes them (docs/cli.md), for the tool, scripts and an interactive
 * editor alike.
 *
 * Design note. An edit is written KIND[:key=value,key=value,...] with KIND one of mobius,
 * harmonic, bff, rbf, drop-long, remove. A comma-separated piece without '=' continues the
 * previous value, so lists need no quoting ("remove:nodes=0,5,30"); ';' separates polygon
 * vertices ("harmonic:polygon=0,0;1,0;1,1"). Parsing is strict: every number must be the whole
 * of its piece, an unknown kind or key, a key given twice, a missing required key or a value out
 * of range is an error naming the key. A cs_edit keeps the parameters as written (degrees, the
 * optional ones unset): cs_edit_apply resolves them against the layout it is applied to (the
 * Möbius sphere from the layout's bounding box, BFF corners on its boundary, node indices of the
 * layout at that edit) into a cs_layout_edit (design_family.h) and applies it with
 * cs_layout_apply_edits. cs_edit_format writes an edit back as text that parses to the same edit.
 *
 * The polar-rectangle edits of the annulus (cs_polar_edit, design_family.h) have a text form of
 * their own, KIND:key=value,... with KIND rbf, profile or twist (cs_polar_edit_parse); their
 * values are single numbers, so every comma ends an item. */
#ifndef CSHELL_DESIGN_EDIT_H
#define CSHELL_DESIGN_EDIT_H

#include "cshell/base.h"
#include "cshell/design_family.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Möbius transform (key names in quotes). */
typedef struct cs_edit_mobius {
    double height; /* 'height': sphere centre above the plane (m), default 0 */
    double rx, ry; /* 'rx', 'ry': rotations of the sphere about x then y (degrees), default 0 */
    double radius; /* 'radius': sphere radius (m, > 0); NaN (default): half the diagonal of the
                      layout's bounding box */
    double cx, cy; /* 'cx', 'cy': sphere centre in the plane (m); NaN (default): the centre of
                      the layout's bounding box, each coordinate separately */
} cs_edit_mobius;

/* Harmonic map onto a polygon (layouts with a triangulation: the lattice families). */
typedef struct cs_edit_harmonic {
    int64_t npoly;               /* 'polygon' (required): vertices, >= 3 */
    double *poly;                /* 2 npoly (m), counter-clockwise (positive area); owned */
    cs_harmonic_weights weights; /* 'weights' = cotan | meanvalue, default cotan */
} cs_edit_harmonic;

/* The target of a Boundary First Flattening edit. */
typedef enum cs_edit_bff_mode {
    CS_EDIT_BFF_DISK = 0,    /* 'shape=disk' or no key (default): a disk */
    CS_EDIT_BFF_CORNERS = 1, /* 'corners': a polygon with corners at boundary nodes */
    CS_EDIT_BFF_SCALE = 2    /* 'scale': the boundary log scale factor u = U + GX x + GY y */
} cs_edit_bff_mode;

/* Boundary First Flattening (layouts with a triangulation). */
typedef struct cs_edit_bff {
    cs_edit_bff_mode mode; /* default disk */
    int64_t ncorners;      /* 'corners' (corners mode): >= 3 distinct boundary nodes */
    int64_t *corners;      /* ncorners node indices of the layout at that edit; owned */
    int64_t nangles;       /* 'angles' (corners mode, optional): 0 (default: equal turning
                              angles 360/ncorners) or ncorners */
    double *angles;        /* nangles turning angles (degrees), summing to 360; owned */
    double scale;          /* 'scale' (scale mode): U, default 0 */
    double gradient[2];    /* 'gradient' = GX,GY (scale mode, optional; 1/m), default 0, 0 */
} cs_edit_bff;

/* Remove nodes, then prune dangling ends. */
typedef struct cs_edit_remove {
    int64_t nnodes; /* 'nodes' (required): node indices (>= 0) of the layout at that edit */
    int64_t *nodes; /* nnodes; owned */
} cs_edit_remove;

/* One edit of the language: the kind and its parameters as written. Arrays are owned: release
 * with cs_edit_free. */
typedef struct cs_edit {
    cs_edit_kind kind;
    union {
        cs_edit_mobius mobius;     /* CS_EDIT_MOBIUS ('mobius') */
        cs_edit_harmonic harmonic; /* CS_EDIT_HARMONIC ('harmonic') */
        cs_edit_bff bff;           /* CS_EDIT_BFF ('bff') */
        cs_rbf_point rbf;          /* CS_EDIT_RBF ('rbf'): 'strength' s (m, required; > 0 repels,
                                      < 0 attracts), 'extent' σ (m, > 0, required; NaN in the
                                      default), 'x', 'y' the centre (m), default 0, 0 */
        double drop_length;        /* CS_EDIT_DROP_LONG ('drop-long'): 'length', the longest chord
                                      kept (m, > 0, required; NaN in the default) */
        cs_edit_remove remove;     /* CS_EDIT_REMOVE_NODES ('remove') */
    };
} cs_edit;

/* The defaults of an edit of the given kind (required values unset: NaN or no array). */
cs_edit cs_edit_def_default(cs_edit_kind kind);
/* Free the edit's arrays and zero it (safe on a zeroed or default edit). */
void cs_edit_free(cs_edit *e);
/* The kind's name as written ("mobius", "harmonic", "bff", "rbf", "drop-long", "remove"). */
const char *cs_edit_kind_name(cs_edit_kind kind);

/* Parse spec (KIND[:key=value,...], see the note at the top) into *out (caller frees it with
 * cs_edit_free). CS_ERR_INVALID on any error, with a message naming the kind or key and the
 * problem (e.g. "key 'strength': 'lots' is not a number"), without the spec itself: the caller
 * says where it came from. On failure *out holds nothing to free. */
cs_status cs_edit_parse(const char *spec, cs_edit *out, cs_error *err);
/* The edit as text that cs_edit_parse reads back to the same edit (kind, then the required
 * keys and the optional ones that differ from their defaults, numbers in the shortest form that
 * reads back exactly); free with cs_free. NULL when e is invalid (cs_edit_check) or out of
 * memory. */
char *cs_edit_format(const cs_edit *e, cs_error *err);
/* Check an edit's values without a layout (what cs_edit_parse checks on the text): finite
 * numbers, the ranges and required values above, polygon and BFF corner rules. */
cs_status cs_edit_check(const cs_edit *e, cs_error *err);
/* Apply e to L (in/out): the parameters resolved against L as it is now (see the note at the
 * top), then cs_layout_apply_edits. CS_ERR_INVALID for an edit that does not fit the layout (a
 * harmonic or BFF edit without a triangulation, a BFF corner off the boundary, a node that does
 * not exist, a map that folds the layout: messages name the key or the cell), CS_ERR_NUMERIC
 * when a map breaks down (a point sent to infinity), CS_ERR_NOMEM. */
cs_status cs_edit_apply(cs_layout *L, const cs_edit *e, cs_error *err);

/* Parse a polar-rectangle edit of the annulus: rbf:strength=S,extent=E[,theta=DEG,rho=R] (S and
 * E required, E > 0; theta in degrees, default 0, 0), profile:power=P (P > 0), twist:angle=DEG
 * (see cs_polar_edit). Degrees are turned into radians. CS_ERR_INVALID with a message naming
 * the kind or key, without the spec. */
cs_status cs_polar_edit_parse(const char *spec, cs_polar_edit *out, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
