/* cshell — B-spline surface patches S(u, v) on [0, 1]², polynomial or rational: the target
 * surfaces of inverse design (thesis §3.6, Appendix A.5: planarization takes "a smooth surface
 * patch S : [0, 1]² → R³").
 *
 * Design note. A patch has degrees p (along u) and q (along v), n_u × n_v control points P_ij
 * (i along u, j along v), optional weights w_ij > 0 and one knot vector per direction (n_u + p + 1
 * and n_v + q + 1 non-decreasing knots whose domain [t_p, t_{n}] is exactly [0, 1]; interior
 * knots of multiplicity at most the degree, so S is continuous):
 *   S(u, v) = Σ_ij N_i,p(u) N_j,q(v) w_ij P_ij / Σ_ij N_i,p(u) N_j,q(v) w_ij
 * (w = 1: the polynomial patch). Evaluation returns S and its first and second partial
 * derivatives exactly: the basis functions and their derivatives by the Cox–de Boor recurrence
 * (Piegl & Tiller, The NURBS Book, 2nd ed., A2.2–A2.3), the homogeneous derivatives summed over
 * the (p + 1)(q + 1) active control points, the rational ones by the quotient rule (A4.4). At an
 * interior knot the derivatives are those of the span to its right (at u = 1 the last span's):
 * one-sided where the patch is only C^k there. Parameters outside [0, 1] are clamped to it.
 *
 * Limits (checked at creation): degrees 1..CS_SURFACE_MAX_DEGREE, at most CS_SURFACE_MAX_CONTROL
 * control points per direction and CS_SURFACE_MAX_POINTS in all, coordinates finite and at most
 * 1e150 in magnitude, weights in [1e-100, 1e100] (their ratios stay far inside double range).
 *
 * A patch is immutable once made: any number of threads may evaluate one at once; evaluation
 * allocates nothing. */
#ifndef CSHELL_SURFACE_H
#define CSHELL_SURFACE_H

#include "cshell/base.h"
#include "cshell/trimesh.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_SURFACE_MAX_DEGREE 9
#define CS_SURFACE_MAX_CONTROL 10000
#define CS_SURFACE_MAX_POINTS 1000000

/* What to build a patch from (arrays copied). */
typedef struct cs_surface_def {
    int degree[2];          /* p, q (along u, v), 1..CS_SURFACE_MAX_DEGREE; default 3, 3 */
    int64_t ncontrol[2];    /* n_u, n_v control points, each > its degree */
    const double *knots[2]; /* n_u + p + 1 and n_v + q + 1 knots, domain [0, 1] (design note) */
    const double *points;   /* 3 n_u n_v coordinates (m), P_ij at 3 (j n_u + i) */
    const double *weights;  /* n_u n_v weights w_ij at j n_u + i, or NULL (polynomial patch) */
} cs_surface_def;

/* Defaults: bicubic, no control points or knots (to be set). */
cs_surface_def cs_surface_def_default(void);

typedef struct cs_surface cs_surface;

/* Check and copy def. Errors (CS_ERR_INVALID) name the first problem ("surface: knots_v[4]: 0.3
 * is below the knot before it (0.5)"). NULL on error. */
cs_surface *cs_surface_create(const cs_surface_def *def, cs_error *err);
/* ---- Mesh charts ------------------------------------------------------------------------
 * A surface can also be a triangle mesh with texture coordinates (an OBJ with vt): its uv
 * coordinates, scaled to [0, 1]² by their bounding box, are the chart. S(u, v) is the point of the
 * triangle holding (u, v) in uv space, interpolated linearly (barycentric coordinates); a (u, v)
 * outside every uv triangle takes the nearest point of the chart. S is continuous and piecewise
 * linear: its first derivatives are the triangle's (constant per triangle, jumping across
 * edges), its second derivatives zero, so E_eq of the planarization sees a surface without
 * curvature inside each triangle (docs/inverse.md "Mesh surfaces"). Area and bounding box are the
 * mesh's. A chart has no control points: degree and ncontrol are 0, knots, points and weights
 * NULL, and it cannot be written as cshell.surface/1. */
/* The chart of mesh (copied); name in messages. CS_ERR_INVALID for a mesh without texture
 * coordinates or whose uv triangles are all flat. NULL on error. */
cs_surface *cs_surface_from_mesh(const cs_trimesh *mesh, const char *name, cs_error *err);
/* Whether s is a mesh chart. */
bool cs_surface_is_chart(const cs_surface *s);

/* Free a patch and null the pointer (accepts a pointer to NULL). */
void cs_surface_destroy(cs_surface **s);

/* Degree along direction dir (0: u, 1: v). */
int cs_surface_degree(const cs_surface *s, int dir);
/* Control points along direction dir. */
int64_t cs_surface_ncontrol(const cs_surface *s, int dir);
/* Knots along direction dir (ncontrol + degree + 1 entries, owned by s). */
const double *cs_surface_knots(const cs_surface *s, int dir);
/* Control points, 3 per point in the layout of cs_surface_def (owned by s). */
const double *cs_surface_points(const cs_surface *s);
/* Weights (layout of cs_surface_def, owned by s), or NULL for a polynomial patch. */
const double *cs_surface_weights(const cs_surface *s);

/* S and its partial derivatives at (u, v). */
typedef struct cs_surface_point {
    double S[3];
    double Su[3], Sv[3];
    double Suu[3], Suv[3], Svv[3];
} cs_surface_point;

/* Evaluate S with its first and second derivatives at (u, v) (clamped to [0, 1]; finite u, v:
 * a NaN is a caller bug). */
void cs_surface_eval(const cs_surface *s, double u, double v, cs_surface_point *out);
/* S(u, v) alone (same clamping). */
void cs_surface_position(const cs_surface *s, double u, double v, double x[3]);
/* Unit normal Su × Sv / |Su × Sv| at (u, v); false (n = 0) where the patch is singular there. */
bool cs_surface_normal(const cs_surface *s, double u, double v, double n[3]);
/* Area ∫∫ |Su × Sv| du dv (m²): Gauss–Legendre, 6 × 6 points on each knot cell halved in both
 * directions (exact to rounding for the usual smooth patches; see the tests). */
double cs_surface_area(const cs_surface *s);
/* Axis-aligned bounding box of the control points (it contains the patch). */
void cs_surface_bbox(const cs_surface *s, double lo[3], double hi[3]);

/* The patch sampled on a uniform (nu + 1) × (nv + 1) grid of parameters as a triangle mesh
 * (vertex (i, j) at (i/nu, j/nv) with those texture coordinates, each cell split into two
 * triangles along the diagonal from (i, j) to (i + 1, j + 1), oriented by Su × Sv; cells that
 * collapse to zero area, e.g. at a pole, are dropped). nu, nv in 1..4096. NULL on error. */
cs_trimesh *cs_surface_mesh(const cs_surface *s, int64_t nu, int64_t nv, cs_error *err);

/* ---- Fitting ----------------------------------------------------------------------------- */

/* A least-squares fit to a grid of samples. */
typedef struct cs_surface_fit_def {
    int64_t nsamples[2];  /* m_u, m_v samples, each >= 2; sample (i, j) at (u, v) = (i/(m_u-1), j/(m_v-1)) */
    const double *samples;/* 3 m_u m_v coordinates, sample (i, j) at 3 (j m_u + i) */
    int degree[2];        /* default 3, 3 */
    int64_t ncontrol[2];  /* control points per direction, degree < n <= m; default 8, 8 */
} cs_surface_fit_def;

/* Defaults: bicubic with 8 × 8 control points, no samples (to be set). */
cs_surface_fit_def cs_surface_fit_def_default(void);
/* The polynomial patch with clamped uniform knots that minimizes Σ |S(u_i, v_j) − X_ij|² over the
 * samples (separable: the tensor-product normal equations are solved along u, then along v);
 * max_error (may be NULL) gets the largest distance |S(u_i, v_j) − X_ij| (m). NULL on error. */
cs_surface *cs_surface_fit(const cs_surface_fit_def *def, double *max_error, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
