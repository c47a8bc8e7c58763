/* cshell internal — Saint-Venant warping function of a cross-section.
 *
 * Design note: the warping function ψ solves Δψ = 0 in Ω with ∇ψ·n = (v, -u)·n on ∂Ω
 * (thesis §2.1; Timoshenko & Goodier, Theory of Elasticity, §104). It is
 * discretized with quadratic (P2, 6-node) triangles on a csi_mesh2d whose
 * coordinates are already centroidal: the stiffness and the energies are
 * integrated exactly (their integrands are quadratic on straight triangles),
 * the boundary load with Gauss quadrature on each boundary edge. The Neumann
 * problem fixes ψ only up to a constant: one node is pinned, the system is
 * solved with the CHOLMOD backend and the mean is then removed. */
#ifndef CS_SECTION_WARPING_H
#define CS_SECTION_WARPING_H

#include "cshell/base.h"
#include "section/mesh2d.h"

/* P2 warping solution on a triangle mesh. */
typedef struct csi_warping {
    int nv;          /* mesh vertices (the first nv nodes) */
    int nnode;       /* nodes: vertices, then one midpoint per mesh edge */
    double *xy;      /* 2 nnode node coordinates */
    int nt;          /* triangles */
    int *tri6;       /* 6 nt nodes per triangle: corners (counter-clockwise), then the
                        midpoints of edges (0,1), (1,2), (2,0) */
    double *psi;     /* nnode nodal values of ψ, zero mean over the section */
    double *grad;    /* 2 nnode: ∇ψ at each node, averaged over the triangles sharing it */
    int64_t *edges;  /* sorted keys of the mesh edges (midpoint node = nv + position) */
    double J;        /* ∫ |(-v, u) + ∇ψ|² dA */
    double J_energy; /* ∫ (u² + v²) dA - ∫ |∇ψ|² dA, equal to J at the Galerkin solution */
    double polar;    /* ∫ (u² + v²) dA over the mesh */
    double area;     /* mesh area */
    double lo[2];    /* origin of the point-location grid */
    double cell;     /* grid cell size */
    int gx, gy;      /* grid cells per direction */
    int *cell_start; /* gx gy + 1 offsets into cell_tri */
    int *cell_tri;   /* triangles overlapping each cell */
} csi_warping;

/* Solve for ψ on mesh m (centroidal coordinates) and integrate J. On failure w is empty. */
cs_status csi_warping_solve(const csi_mesh2d *m, csi_warping *w, cs_error *err);
/* Node at the midpoint of mesh edge (a, b), or -1 when (a, b) is not an edge. */
int csi_warping_midpoint(const csi_warping *w, int a, int b);
/* ψ at point p by P2 interpolation in the containing triangle; 0 outside the mesh. */
double csi_warping_value(const csi_warping *w, const double p[2]);
/* Scale a solution to the mesh scaled by 2^e (csi_mesh2d_scale): coordinates and ∇ψ by 2^e,
 * ψ and the area by 2^(2e), J and the polar moment by 2^(4e); the point-location grid follows. */
void csi_warping_scale(csi_warping *w, int e);
/* Release a solution and empty it. */
void csi_warping_free(csi_warping *w);

#endif
