/* Helpers shared between the kit's library files (cshell/kit.h). */
#ifndef CSHELL_KIT_INTERNAL_H
#define CSHELL_KIT_INTERNAL_H

#include "cshell/kit.h"

/* One segment of a rationalized linkage (C-shells and orthogonal grids). */
typedef struct csi_kit_seg {
    int64_t ja, jb;          /* joints at its ends, -1 for a free end */
    int64_t var_in, var_out; /* q̃ index of the piece touching the start / end joint (-1: free end) */
    int64_t var_angle;       /* q̃ index of the corner angle, -1 without corner */
    int64_t n1;              /* inner edges of the first piece (joint-joint segments) */
    double len_a, len_b;     /* rest lengths of the joint edges at the start / end joint */
    double corner[3];        /* the initial corner (joint-joint segments) */
} csi_kit_seg;

/* A rationalized linkage: straight pieces joined at one rigid corner between neighbouring joints
 * (cshell/kit.h design note). The layouts differ per structure (src/kit/rational.c: flat C-shell
 * layouts; src/kit/ortho.c: orthogonal grids on a surface); elements, rest map and corners are
 * shared. */
struct cs_kit_rational {
    cs_kit_rational_def def;
    cs_linkage *lk;
    int64_t ns, N, nv, nel, fallbacks, np;
    int corner_axis; /* component of κ̄ holding the corner's turn: 0 about d2 (C-shells), 1 about d1 */
    int ncoords;     /* coordinates of the state's vertices taken from the layout: 2 (xy) or 3 */
    csi_kit_seg *seg;
    double *q0;
    cs_kit_element *el;
    double *p_base; /* the linkage's rest parameters on the initial layout (twists, scales kept) */
};

/* A rationalization of the linkage definition flat (its segments in rod order): the elements and
 * their q̃ indices (cshell/kit.h), q0 zero, no linkage yet. CS_ERR_INVALID for a bad def. */
cs_kit_rational *csi_kit_rational_alloc(const cs_linkage_def *flat, const cs_kit_rational_def *def, int corner_axis,
                                        int ncoords, cs_error *err);
/* Split the inner edges of joint-joint segment s between its pieces L1, L2 (r->seg[s].n1). */
void csi_kit_rational_split(cs_kit_rational *r, int64_t s, double L1, double L2);
/* Build the linkage of lay (flat's definition with every segment's polyline replaced by its
 * straight pieces: 3 points joint, corner, joint, or 2 for a free end) once the layout has set
 * q0, the corners and n1: corner stiffening, the linkage, r(q0), and the state's vertices on the
 * pieces (the corner on a vertex). segs (lay's segments) get their edge properties here. */
cs_status csi_kit_rational_finish(cs_kit_rational *r, const cs_linkage_def *flat, cs_linkage_def *lay,
                                  cs_linkage_segment_def *segs, cs_error *err);
/* The rest and deployed equilibrium solves' options: the def's Newton options with gtol_abs raised to
 * 1e-11 Y V0 / Σ l̄ (cs_kit_rational_def.newton). */
cs_newton_def csi_kit_rational_newton_def(const cs_kit_rational *r);
/* The largest half joint edge of the pieces: every length of q̃ must exceed it. */
double csi_kit_rational_min_length(const cs_kit_rational *r);

/* A design's job of cs_kit_opt (k: the design), its status returned. */
typedef cs_status (*csi_kit_job)(void *ctx, int k, cs_error *err);
/* Run job on the designs first .. last - 1 with up to threads threads (the caller's one among them),
 * each design on one thread, BLAS and OpenMP at one thread meanwhile (restored after); st[k] and
 * errs[k] per design. */
void csi_kit_parallel_run(int threads, int first, int last, csi_kit_job job, void *ctx, cs_status *st, cs_error *errs);
/* The first of the designs that process p of nprocs evaluates (p = nprocs: nd). */
int csi_kit_parallel_first(int nd, int p, int nprocs);

#endif
