/* Internals of the planarization (cshell/planarize.h) shared by its files: the grid and its
 * initialization (plan_grid.c), the geometric terms and the constraint (plan_terms.c), the
 * equilibrium term (plan_equilibrium.c), evaluation, metrics and the solve (planarize.c). */
#ifndef CS_INVERSE_PLANARIZE_INTERNAL_H
#define CS_INVERSE_PLANARIZE_INTERNAL_H

#include "cshell/planarize.h"
#include "cshell/sparse.h"

/* The surface at one joint: S, S_u, S_v, and the second derivatives for the normal's. */
typedef struct csi_plan_point {
    cs_surface_point s;
    double n[3];  /* unit normal S_u × S_v / |S_u × S_v| */
    double len;   /* |S_u × S_v| */
} csi_plan_point;

struct cs_planarize {
    cs_planarize_def def;
    const cs_surface *surface;
    int64_t nj, nc, ne, nq, na, nb; /* joints, curves, edges, quadrilaterals, joints on two curves, boundary joints */
    int64_t *cstart, *cnodes;       /* curve c: cnodes[cstart[c] .. cstart[c + 1]) */
    int *cfam;                      /* nc: 0 (A) or 1 (B) */
    int64_t *edges;                 /* 2 ne: consecutive joints of a curve */
    int64_t *quads;                 /* 4 nq: corners 1..4 counter-clockwise */
    int64_t *angles;                /* 5 na: joint, A previous, A next, B previous, B next (the joint
                                       itself at a curve's end) */
    bool *boundary;                 /* nj */
    int64_t *bnodes;                /* nb boundary joints */
    double *btarget;                /* 3 nb: their initial places on the surface */
    double *x0;                     /* the initialization (4 nj) */
    double l0;                      /* mean curve length on the surface at the start (m) */
    double h;                       /* mean flat edge length at the start (m) */
    double area, aref;              /* |S| (m²); mean initial flat quadrilateral area (m²) */
    double zscale[2];               /* grid spacing scales of u and v: cols − 1, rows − 1 */
    /* the straight-segment linkage of E_eq: one rod per curve */
    cs_rod **rods;
    cs_sparse **hess;               /* each rod's Hessian pattern */
    int64_t maxvars;                /* largest rod's variables */
    /* scratch of an evaluation */
    csi_plan_point *pts;            /* nj */
    double *cbar;                   /* 3 nj deployed joints */
    double *gbar;                   /* 3 nj: ∂E/∂c̄ accumulated */
    double *r, *galpha, *hr;        /* 3 nj: residual, ∂ᾱ/∂c̄, (∂²ᾱ/∂c̄²) r */
    double *rod_x, *rod_g, *rod_p, *rod_gp, *rod_w, *rod_tmp; /* maxvars (rod_p, rod_gp: parameters) */
    double *rod_H;                  /* maxvars² dense Hessian */
    double *rod_F;                  /* maxvars² the Cholesky factor of its θθ block */
    double *rod_theta;              /* nc × (its edges): θ* of each rod, for the gradient pass */
    int64_t *theta_start;           /* nc + 1 */
};

/* Surface points, normals and deployed joints at x into p->pts, p->cbar; false where the
 * surface has no normal. */
bool csi_plan_surface(cs_planarize *p, const double *x);

/* E_len, E_α, E_bnd at x from p->cbar and p->pts; when gflat (2 nj) and gbar (3 nj) and guv
 * (2 nj, the terms' direct dependence on u, v: the normal of E_α) are not NULL, their gradients
 * are added. */
void csi_plan_geometry_terms(const cs_planarize *p, const double *x, cs_planarize_terms *t, double *gflat,
                             double *gbar, double *guv);
/* Signed angle in the plane from a to b. */
double csi_plan_angle2(const double a[2], const double b[2]);
/* The opening angles of the flat joints on two curves (na entries, rad). */
void csi_plan_flat_angles(const cs_planarize *p, const double *x, double *out);

/* E_eq at x (p->cbar and p->pts set); with gflat (2 nj) and gbar (3 nj) not NULL its gradient is
 * added. r (3 nj residual forces, N) and *lambda (λ*) are left in p->r. CS_NOT_CONVERGED when
 * the rods cannot be set up at x or θ* is not found. */
cs_status csi_plan_equilibrium(cs_planarize *p, const double *x, double *energy, double *lambda, double *gflat,
                               double *gbar, cs_error *err);
/* The mean deployed opening angle ᾱ at p->cbar. */
double csi_plan_mean_angle(const cs_planarize *p);

#endif
