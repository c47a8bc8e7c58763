/* The axial couple's potential on one edge (docs/equations.md "Point couples"), shared by the rod
 * problem's point couples (src/rod/rod_problem.c) and the couples at a linkage's rod vertices
 * (src/linkage/loads.c). A share w M of a couple on an edge with reference tangent t̄ splits into
 * M∥ = (M·t̄) t̄ and M⊥ = M − M∥; its potential is
 *   V = −(w |M⊥| φ + w (M·t̄) θ),   φ = atan2(q·e, p·e),  p = t̄,  q = M⊥/|M⊥| × t̄,
 * φ the turn of the edge vector e about the fixed axis M⊥ from t̄, θ the edge's material angle. */
#ifndef CS_ROD_AXIAL_COUPLE_H
#define CS_ROD_AXIAL_COUPLE_H

/* One share of a couple on one edge. */
typedef struct csi_axial_couple {
    double mperp, mpar; /* w |M⊥| and w (M·t̄) */
    double p[3], q[3];  /* the plane of φ */
    double phi;         /* the branch of the unwrapping: φ is taken nearest it (0 at the start) */
} csi_axial_couple;

/* The share w m on an edge of unit reference tangent t. */
void csi_axial_couple_init(csi_axial_couple *c, double w, const double m[3], const double t[3]);
/* φ at edge vector e, unwrapped nearest c->phi; its plane coordinates X = p·e, Y = q·e. */
double csi_axial_couple_angle(const csi_axial_couple *c, const double e[3], double *X, double *Y);
/* ge = ∂(mperp φ)/∂e at plane coordinates X, Y (0 where X = Y = 0: e along the axis). */
void csi_axial_couple_gradient(const csi_axial_couple *c, double X, double Y, double ge[3]);
/* H (3 x 3, row-major) = ∂²(mperp φ)/∂e² at X, Y: mperp (2XY (p pᵀ − q qᵀ) + (Y² − X²)(p qᵀ + q pᵀ)) / r⁴. */
void csi_axial_couple_hessian(const csi_axial_couple *c, double X, double Y, double H[9]);

#endif
