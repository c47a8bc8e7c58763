/* cshell — a topology family chosen by name with its options as text: the family options of
 * `cshell generate` (docs/cli.md), for the tool, scripts and an interactive editor alike.
 *
 * Design note. A cs_family_def holds the parameters of every family at once (units as written:
 * metres and degrees), so that options can be read before the family is known, as on a command
 * line; cs_family_layout builds the layout of its kind (cs_layout_lattice, cs_layout_annulus,
 * cs_layout_annulus_polar, cs_layout_ring of design_family.h). The options are named as the
 * options of `cshell generate` without their dashes ("nx", "r-inner", "polar-edit"), and the
 * messages name them as options ("option '--nx': '1' is not an integer in [2, 10000]"). Every
 * range below is checked both when an option is set from text (cs_family_def_set) and on the
 * whole definition (cs_family_def_check, also done by cs_family_layout). */
#ifndef CSHELL_DESIGN_FAMILY_DEF_H
#define CSHELL_DESIGN_FAMILY_DEF_H

#include "cshell/base.h"
#include "cshell/design_family.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cs_family_kind {
    CS_FAMILY_LATTICE = 0, /* "lattice": rectangular cells, rows (family A) and columns (B) */
    CS_FAMILY_RHOMBIC = 1, /* "rhombic": rhombic cells, curves along the grid's diagonals */
    CS_FAMILY_ANNULUS = 2, /* "annulus": rings and radial curves, or spirals (rhombic) */
    CS_FAMILY_RING = 3     /* "ring": one curve r(s), θ(s) copied about the origin */
} cs_family_kind;

/* A family and its parameters (option names in quotes; [a, b] ranges are checked). */
typedef struct cs_family_def {
    cs_family_kind kind;
    /* lattice, rhombic (cs_lattice_def) */
    int64_t nx, ny;         /* 'nx', 'ny': grid points in [2, 10000], default 6 x 6 */
    double dx, dy;          /* 'dx', 'dy': spacing (m) > 0, default 0.1 */
    double rotation;        /* 'rotation' (degrees, finite), default 0: about the grid centre, or
                               with an origin about grid point (0, 0) */
    bool has_origin;        /* 'origin' X,Y sets it; default false: the grid centred on 0 */
    double origin[2];       /* position of grid point (0, 0) (m) when has_origin */
    /* annulus (cs_annulus_def, cs_polar_edit) */
    int64_t nangular;       /* 'nangular': joints per ring in [3, 100000], even when rhombic;
                               default 12 */
    int64_t nrings;         /* 'nrings': rings in [2, 100000], default 4 */
    bool rhombic;           /* 'rhombic' (a flag): spiral curves, default false */
    double seam_stub;       /* 'seam-stub': free ends at the seam, fraction of its arc in
                               [0, 0.5), default 0.25; setting it asks for the seam */
    bool closed;            /* 'closed' (a flag): closed rings without a seam (the default; the
                               flag refuses '--seam' and '--rhombic') */
    bool seam;              /* 'seam' (a flag): rings cut at a seam with stubs instead */
    int64_t npolar;         /* 'polar-edit' (repeated, at most 64): polar-rectangle edits in */
    cs_polar_edit *polar;   /* order (cs_polar_edit_parse); owned: cs_family_def_free */
    /* ring (cs_ring_def with θ(s) = twist s^power) */
    int64_t ncopies;        /* 'copies': in [2, 100000], default 8 */
    double twist;           /* 'twist': θ(1) - θ(0) (degrees) > 0, at least 180 / ncopies;
                               default 90 */
    double power;           /* 'power' > 0, default 1 */
    /* annulus, ring */
    double r_inner;         /* 'r-inner' (m) >= 0 (> 0 for an annulus); NaN (default): the
                               family's, annulus 0.15, ring 0.1 */
    double r_outer;         /* 'r-outer' (m) > r_inner; NaN (default): 0.3 */
    /* every family */
    int64_t control_points; /* 'control-points': k per segment in [0, 100], default 1 */
} cs_family_def;

/* Whether the annulus of def has closed rings: not rhombic, and no '--seam' (nor '--seam-stub'). */
bool cs_family_annulus_closed(const cs_family_def *def);
/* The defaults above for a family of the given kind. */
cs_family_def cs_family_def_default(cs_family_kind kind);
/* Free the polar edits and zero the definition (safe on a zeroed one). */
void cs_family_def_free(cs_family_def *def);
/* The family's name ("lattice", "rhombic", "annulus", "ring"). */
const char *cs_family_kind_name(cs_family_kind kind);
/* The family named name; CS_ERR_INVALID "unknown family '...' (families: ...)" otherwise. */
cs_status cs_family_kind_parse(const char *name, cs_family_kind *out, cs_error *err);
/* The families that take option name, as a mask of bits 1 << kind; 0 when name is not a
 * family option. */
unsigned cs_family_option_kinds(const char *name);
/* True when option name is a flag (takes no value). */
bool cs_family_option_is_flag(const char *name);
/* Set option name (without dashes) from its text value (NULL for a flag) for whichever family
 * takes it: the number must be the whole text and in the option's range. CS_ERR_INVALID with
 * a message naming the option; CS_ERR_NOMEM. */
cs_status cs_family_def_set(cs_family_def *def, const char *name, const char *value, cs_error *err);
/* Check the options of def's family: the ranges above and the rules between them (an even
 * nangular when rhombic, r_inner < r_outer, enough twist for the copies). */
cs_status cs_family_def_check(const cs_family_def *def, cs_error *err);
/* The layout of def's family (after cs_family_def_check). A failure of the family's builder is
 * reported as "<family>: <its message>". */
cs_status cs_family_layout(const cs_family_def *def, cs_layout *out, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
