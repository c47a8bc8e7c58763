/* cshell — named target surfaces from a few parameters, as B-spline patches (cshell/surface.h):
 * the inputs of inverse design (thesis §3.6) for trying the pipeline without a modeller.
 *
 * Design note. Every shape stands on a plan centred on the origin, x = size (u − ½) (the vault:
 * across its span), y = size (v − ½) (the vault: length (v − ½) along its axis), z up:
 *   dome    spherical cap through the four plan corners (z = 0) with its apex `height` above
 *           them (height at most the half diagonal size/√2: a hemisphere), least-squares fitted
 *   saddle  hyperbolic paraboloid z = height ((2u − 1)² − (2v − 1)²): exact, biquadratic
 *   vault   barrel vault: a circular arc of span `size` and rise `height` (at most size/2, a half
 *           circle) swept along y: exact, two rational quadratic arcs in u, linear in v
 *   bumps   a flat square with bumps × bumps Gaussian bumps of `height`, centred on the cells of a
 *           regular grid, standard deviation bump_width times the cell size, least-squares fitted
 * The fitted shapes sample the closed form on samples × samples parameters and fit a bicubic
 * patch with control_points × control_points control points (cs_surface_fit); the fit's largest
 * deviation at the samples is returned. */
#ifndef CSHELL_SURFACE_SHAPE_H
#define CSHELL_SURFACE_SHAPE_H

#include "cshell/base.h"
#include "cshell/surface.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cs_surface_kind {
    CS_SURFACE_DOME = 0,
    CS_SURFACE_SADDLE = 1,
    CS_SURFACE_VAULT = 2,
    CS_SURFACE_BUMPS = 3
} cs_surface_kind;

/* The parameters of a shape (lengths in metres). */
typedef struct cs_surface_shape_def {
    cs_surface_kind kind;
    double size;            /* side of the square plan; the vault's span; default 1 */
    double length;          /* vault: length along its axis; default 0 = size */
    double height;          /* apex (dome), corner-to-ridge rise (saddle), rise (vault), bump height; default 0.3 */
    int64_t bumps;          /* bumps: bumps per side, 1..16; default 2 */
    double bump_width;      /* bumps: standard deviation / cell size, in (0, 2]; default 0.3 */
    int64_t control_points; /* fitted shapes: control points per direction, 4..200; default 12 */
    int64_t samples;        /* fitted shapes: samples per direction, control_points..2000; default 64 */
} cs_surface_shape_def;

/* Defaults for kind (documented per field). */
cs_surface_shape_def cs_surface_shape_def_default(cs_surface_kind kind);
/* Name of a kind ("dome", "saddle", "vault", "bumps"). */
const char *cs_surface_kind_name(cs_surface_kind kind);
/* Kind by name; false when unknown. */
bool cs_surface_kind_from_name(const char *name, cs_surface_kind *out);
/* The patch of def (CS_ERR_INVALID names the parameter out of range, e.g. "dome: height 0.9 is
 * above the half diagonal 0.707107 of the plan"); fit_error (may be NULL) gets the largest
 * deviation of a fitted shape at its samples (m), 0 for the exact ones. NULL on error. */
cs_surface *cs_surface_shape(const cs_surface_shape_def *def, double *fit_error, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
