/* cshell — beam cross-sections: area, area moments, torsion constant and the
 * Saint-Venant warping function, and stress sampling on the section boundary.
 *
 * Design note: section coordinates (u, v) are measured from the centroid, u along
 * the rod's first material director d1 and v along d2. Area and moments are exact
 * (closed forms for rectangle and ellipse; Green's theorem for polygons, which
 * covers the L-shape). The torsion constant J = ∫ |(-v, u) + ∇ψ|² dA uses the
 * warping function ψ: Δψ = 0 in Ω, ∇ψ·n = (v, -u)·n on ∂Ω (thesis §2.1), solved
 * with quadratic (P2) triangle finite elements on a conforming Delaunay mesh of
 * the section (the ellipse on a polygon of equal area). ψ is kept so stresses can
 * be sampled later (thesis Appendix A.3). */
#ifndef CSHELL_SECTION_H
#define CSHELL_SECTION_H

#include "cshell/base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum cs_section_kind {
    CS_SECTION_RECTANGLE = 0, /* width along u, height along v */
    CS_SECTION_ELLIPSE = 1,   /* full axis lengths width (u) and height (v) */
    CS_SECTION_L = 2,         /* L-shape in its width x height bounding box (centred on the input origin),
                                 legs of given thickness, the corner of the L at (-width/2, -height/2) */
    CS_SECTION_POLYGON = 3    /* arbitrary simple polygon (either orientation) */
} cs_section_kind;

/* How to build a section. */
typedef struct cs_section_def {
    cs_section_kind kind; /* default CS_SECTION_RECTANGLE */
    double width;         /* extent along u (m); default 0.01 */
    double height;        /* extent along v (m); default 0.002 */
    double thickness;     /* L-shape leg thickness (m); default 0 (must be set for L) */
    int polygon_count;    /* number of polygon vertices (CS_SECTION_POLYGON) */
    const double *polygon; /* polygon vertices as (u, v) pairs, any origin; copied */
    int ellipse_segments; /* boundary segments of the ellipse mesh (a polygon of equal area); in [8, 100000]; default 96 */
    double mesh_size;     /* target FEM element size relative to the smaller bounding-box side (L: to the
                             thickness); in [0.001, 1]; default 0.1 */
} cs_section_def;

/* Default definition (a 10 mm x 2 mm rectangle). */
cs_section_def cs_section_def_default(void);

/* Geometric properties of a section, about its centroid. */
typedef struct cs_section_props {
    double area;        /* A (m^2) */
    double centroid[2]; /* centroid in the input coordinates (polygon / L); 0 for symmetric shapes */
    double I_uu;        /* ∫ u² dA (resists bending about d2) */
    double I_uv;        /* ∫ u v dA */
    double I_vv;        /* ∫ v² dA (resists bending about d1) */
    double J;           /* torsion constant ∫ |(-v, u) + ∇ψ|² dA (FEM: the mesh's J/polar times polar) */
    double polar;       /* I_uu + I_vv, an upper bound of J */
    double max_radius;  /* largest distance from the centroid to the boundary */
} cs_section_props;

/* A built section with its mesh and warping function. */
typedef struct cs_section cs_section;

/* Build a section: validate the definition, mesh it, solve for ψ, compute properties. */
cs_section *cs_section_create(const cs_section_def *def, cs_error *err);
/* Free a section and null the pointer. */
void cs_section_destroy(cs_section **s);
/* Properties (owned by the section). */
const cs_section_props *cs_section_properties(const cs_section *s);
/* Outline polygon (section-owned): (u, v) pairs about the centroid, counter-clockwise (the
 * ellipse as its polygon); returns the vertex count (0 for NULL). */
int cs_section_outline(const cs_section *s, const double **uv);
/* Number of boundary sample points used for stress evaluation. */
int cs_section_boundary_count(const cs_section *s);
/* Boundary sample k: position (u, v) about the centroid and ∇ψ there. */
void cs_section_boundary_sample(const cs_section *s, int k, double uv[2], double grad_psi[2]);
/* Mesh size for diagnostics: number of nodes (P2: vertices and edge midpoints) and triangles of the FEM mesh. */
void cs_section_mesh_size(const cs_section *s, int *nodes, int *triangles);
/* Corner mesh (section-owned): vertex (u, v) pairs about the centroid, 3 CCW corners per triangle; returns the triangle count. */
int cs_section_mesh(const cs_section *s, const double **xy, const int **tri);
/* Warping function at a point (u, v) about the centroid, interpolated from the FEM
 * solution (0 outside the section); ψ has zero mean over the section. */
double cs_section_warping(const cs_section *s, const double uv[2]);

/* Strain state of a rod cross-section (per unit length quantities). */
typedef struct cs_section_strain {
    double axial;    /* axial strain ε = l/l̄ - 1 */
    double kappa[2]; /* curvature (κ1, κ2) per unit length in the material frame (κ - κ̄)/ℓ̄ */
    double twist;    /* twist rate τ per unit length (m - m̄)/ℓ̄ */
} cs_section_strain;

/* Maximum von Mises stress over the boundary samples (Appendix A.3; NaN for NULL arguments):
 * σ_zz = E (ε - u κ1 - v κ2), shear G τ (∂ψ/∂u - v, ∂ψ/∂v + u), σ_v² = σ_zz² + 3|shear|². */
double cs_section_max_von_mises(const cs_section *s, double youngs, double shear,
                                const cs_section_strain *strain);
/* The same maximum and (grad not NULL) its gradient with respect to the strain's four numbers at
 * the maximizing boundary sample. The maximum is only piecewise smooth: samples that tie exactly
 * (a side of a rectangle under bending about one axis) get the mean of their gradients, and a zero
 * stress, where σ_v = |linear in the strain| has its kink, gets the gradient 0. */
double cs_section_max_von_mises_grad(const cs_section *s, double youngs, double shear,
                                     const cs_section_strain *strain, cs_section_strain *grad);

#ifdef __cplusplus
}
#endif
#endif
