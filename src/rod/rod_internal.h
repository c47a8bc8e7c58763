/* Internal view of a discrete elastic rod, shared by rod.c, the rod problem and the
 * linkage code: storage layout and per-stencil geometry. */
#ifndef CS_ROD_INTERNAL_H
#define CS_ROD_INTERNAL_H

#include "cshell/rod.h"

struct cs_rod {
    int64_t nv, ne, ni;       /* vertices, edges, stencils (open: nv − 1, nv − 2; closed: nv, nv) */
    bool closed;              /* a ring (include/cshell/rod.h, cs_rod_def) */
    double *rest_points;      /* 3 nv */
    cs_rod_edge_props *props; /* ne */
    double *p;                /* rest parameters (layout in rod.h) */
    double *rest_t, *rest_d1; /* rest tangents and rest material directors d1, 3 ne each */
    double *src_t, *src_a;    /* reference frame sources: tangent and director a, 3 ne each */
    double *ref_twist;        /* continuous reference twist at the sources, ni */
    unsigned terms;           /* CS_ROD_* bits of the active energy terms */
};

/* Topology of open and closed rods. Edge j runs from vertex j to csi_rod_edge_head; stencil i
 * (1..ni) joins edges i − 1 and csi_rod_stencil_edge at vertex csi_rod_stencil_vertex. For an open
 * rod these are j + 1, i and i; a closed rod wraps its last edge and stencil to vertex and edge 0. */
static inline int64_t csi_rod_edge_head(const cs_rod *r, int64_t j) { return j + 1 < r->nv ? j + 1 : 0; }
static inline int64_t csi_rod_stencil_edge(const cs_rod *r, int64_t i) { return i < r->ne ? i : 0; }
static inline int64_t csi_rod_stencil_vertex(const cs_rod *r, int64_t i) { return i < r->nv ? i : 0; }
/* The stencil at vertex v, or 0 for an end of an open rod (no bending there). */
static inline int64_t csi_rod_vertex_stencil(const cs_rod *r, int64_t v)
{
    if (r->closed) return v > 0 ? v : r->nv;
    return v > 0 && v < r->nv - 1 ? v : 0;
}

/* Frame data of one edge at some state x. */
typedef struct csi_rod_frame {
    double e[3], t[3], l; /* edge vector, unit tangent, length */
    double a[3], b[3];    /* reference directors */
    double d1[3], d2[3];  /* material directors */
} csi_rod_frame;

/* Geometry of an interior vertex stencil. */
typedef struct csi_rod_stencil {
    csi_rod_frame f[2]; /* edges i-1 and i */
    double kb[3];       /* curvature binormal */
    double kappa[2];    /* material curvature (integrated) */
    double mref, m;     /* reference twist and total twist */
} csi_rod_stencil;

/* Frame of edge j at x; false for a zero-length or flipped edge. */
bool csi_rod_edge_frame(const cs_rod *r, const double *x, int64_t j, csi_rod_frame *f);
/* Stencil i (1..ni) at x; false on degenerate geometry. */
bool csi_rod_stencil_at(const cs_rod *r, const double *x, int64_t i, csi_rod_stencil *s);
/* Gradients in the stencil variables y = (e0, e1, θ0, θ1) (8 entries each) of edge j's own material
 * curvature κ^j = (κb·d2^j, −κb·d1^j) (gk[j][0], gk[j][1]) and of the twist m (gm), exact at the
 * stencil's state with the frames at their sources (the stress's strains, include/cshell/stress.h). */
void csi_rod_stencil_strain_gradients(const csi_rod_stencil *s, double gk[2][2][8], double gm[8]);
/* g += a stencil gradient g8 (in y) of stencil i, mapped to the rod variables
 * (e0 = x_i − x_{i−1}, e1 = x_{i+1} − x_i, θ^{i−1}, θ^i, indices wrapped on closed rods). */
void csi_rod_stencil_gradient_add(const cs_rod *r, int64_t i, const double g8[8], double *g);
/* Averaged stiffness B_i, GJ_i and Voronoi rest length of stencil i. */
void csi_rod_vertex_stiffness(const cs_rod *r, int64_t i, double B[3], double *GJ, double *lbar);

/* Lumped mass of vertex v: half of each adjacent edge's ρA s² l̄ (ρA = 1 kg/m when unit_density). */
double csi_rod_vertex_mass(const cs_rod *r, int64_t v, bool unit_density);

/* Hessian assembly through precomputed positions (no search in the hot loop). */
/* Number of block entries of cs_rod_hessian_add: 36 ne + 121 ni. */
int64_t csi_rod_hessian_npos(const cs_rod *rod);
/* Their positions in h's values (map as in cs_rod_hessian_add; -1 = not stored/added). */
void csi_rod_hessian_positions(const cs_rod *rod, const int64_t *map, const cs_sparse *h, int64_t *pos);
/* hv[pos] += the Hessian blocks at x (bitwise as cs_rod_hessian_add) and, when g is not NULL,
 * g += the gradient (bitwise as cs_rod_gradient_add), in one stencil walk. */
void csi_rod_hessian_gradient_add_at(const cs_rod *rod, const double *x, const int64_t *pos, double *hv, double *g);

#endif
