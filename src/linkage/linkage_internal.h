/* Internal view of a linkage, shared by linkage.c (topology, creation, state) and
 * linkage_model.c (energy, gradient, Hessian assembly, average-angle variables). */
#ifndef CS_LINKAGE_INTERNAL_H
#define CS_LINKAGE_INTERNAL_H

#include "cshell/linkage.h"
#include "linkage/joint.h"

/* One segment: its rod and how its rod variables map to q. */
typedef struct csi_lk_segment {
    cs_rod *rod;
    int64_t nx;            /* rod variables 3 nv + ne */
    int64_t joint[2];      /* start / end joint, -1 for a free end */
    int64_t rod_index;     /* rod (chain of segments) it belongs to */
    csi_joint_end end[2];   /* valid where joint[k] >= 0 */
    int64_t var0, nfree;   /* its free variables in q */
    int64_t *map;          /* nx: rod variable -> q index (plain layout), -1 when a joint controls it */
    int8_t *ctrl;          /* nx: -1 free, else 7 k + r: row r of end k's joint map */
    double *x, *g;         /* scratch rod state and gradient */
    double *xa;            /* rod state at the accepted q */
    /* Hessian assembly */
    cs_sparse *hl;         /* local rod Hessian on the rod's own pattern */
    int64_t *pos;          /* hl->nnz: position in the global pattern of free-free entries, -1 otherwise */
    int64_t nz;            /* local dense block: [joint start 9 | joint end 9 | near free variables] */
    int64_t zoff[2];       /* offset of each end's joint block in z, -1 when absent */
    int64_t *zidx;         /* nz: q index (plain layout) of each z entry */
    int64_t *zloc;         /* nx: z index of a free rod variable coupled to a joint, else -1 */
    int64_t npairs;        /* structurally non-zero pairs (a <= b) of the dense block */
    int32_t *pair;         /* 2 npairs, sorted by row then column */
    int64_t *prow;         /* nz + 1: the pairs of row a are prow[a] .. prow[a + 1] - 1 */
    double *dense;         /* nz * nz scratch */
    int64_t nl;            /* rod variables in entries that touch a joint-controlled one */
    int64_t *lidx;         /* nx: their index in [0, nl), else -1 */
    int64_t *lvar;         /* nl: the rod variable of each */
    double *wl;            /* nl * nl scratch: those entries of the rod Hessian, both triangles */
    double *ml;            /* nl * nz scratch: wl T (T: the pull-back, joint maps and unit rows) */
    int64_t *rpos;         /* csi_rod_hessian_npos: positions of the rod's stencil blocks in hl */
    int8_t *scnt;          /* npairs: entries of the global pattern each dense pair scatters to */
    int64_t *spos;         /* Σ scnt: their positions in the global pattern ... */
    double *scoef;         /* ... and coefficients (expansion products, 2 on a diagonal) */
    /* parallel assembly: what a segment leaves for the ordered sum (linkage_model.c) */
    double J[2][CS_JOINT_END_NX][CS_JV_N]; /* joint-map Jacobians of its ends at the plain state */
    double energy;         /* its rod energy plus the loads' potential */
    cs_rod_energy_terms terms;
    bool ok;               /* its rod state was placed (not degenerate) */
} csi_lk_segment;

typedef struct csi_lk_retract csi_lk_retract;
typedef struct csi_lk_loads csi_lk_loads;
typedef struct csi_lk_cables csi_lk_cables;

struct cs_linkage {
    int64_t nj, ns, nrods, nvars, N;
    int threads;            /* assembly threads (cshell/linkage.h "Parallel assembly") */
    csi_joint *joints;       /* nj */
    csi_lk_segment *segs;    /* ns */
    int *family;            /* nrods: 0 or 1 */
    double *q;              /* accepted state (current mode's variables) */
    double *qp;             /* scratch: state in plain variables */
    double *gp;             /* scratch: gradient in plain variables */
    double *finite_q;       /* the last state whose energy was finite (cs_linkage_energy) */
    bool finite_known;      /* finite_q holds such a state */
    bool *fixed;            /* nvars */
    cs_sparse *pattern;     /* Hessian pattern (current mode) */
    /* average-angle variables */
    int64_t nact;           /* actuated joints (0 in plain mode) */
    int64_t *act;           /* nact joint indices */
    int64_t *act_of_joint;  /* nj: position among the actuated, -1 if not actuated */
    /* attraction of the joint positions to targets (removes rigid motion, thesis §3.4) */
    double attract_k;       /* stiffness (N/m); 0 = off */
    double *attract_target; /* 3 nj, or NULL when off */
    cs_joint_potential potential; /* external joint potential (eval NULL = none) */
    double *pot_x;          /* 3 nj + 3 nj + 9 nj scratch: joint positions, gradient, Hessian blocks */
    csi_lk_retract *retract; /* length-preserving trial points (retract.c), created with the pattern */
    csi_lk_loads *loads;     /* external loads and sliding supports (loads.c), NULL = none */
    csi_lk_cables *cables;   /* cables (cables.c), NULL = none */
    /* rest state (rest_length.c) */
    cs_linkage_rest rest;    /* flat or straight */
    double *seg_len;        /* ns: rest length L_s of every segment (straight), else its layout length */
    double *offsets;        /* 2 nj: stacking offsets of rod A and rod B along each joint normal */
    int64_t *rest_ctrl;     /* 2 nj: segment whose L_s sets the joint edge of slot A, B (straight) */
};

/* The retraction's tables for lk (edges, J Jᵀ pattern and analysis); NULL on failure. */
csi_lk_retract *csi_lk_retract_create(const cs_linkage *lk, cs_error *err);
/* Free it and null the pointer. */
void csi_lk_retract_destroy(csi_lk_retract **rt);
/* q1 (a trial point near the accepted q0) ← q1 with every non-joint edge moved back to its
 * first-order length, by vertex positions only (fixed variables untouched). */
cs_status csi_lk_retract_apply(cs_linkage *lk, const double *q0, double *q1, cs_error *err);

/* Free the loads and null the pointer (loads.c). */
void csi_lk_loads_destroy(csi_lk_loads **l);
/* The loads' potential −λ f_s · x of segment s at its rod state x, or, when g is not NULL, g −= λ f_s
 * (its rod-space gradient, 3 nv entries) and 0 returned. */
double csi_lk_loads_segment(const cs_linkage *lk, int64_t s, const double *x, double *g);
/* The loads' terms in q (joint forces and couples, hold torque, rod-vertex couples): energy at q;
 * adds the gradient into g and the Hessian into h when non-NULL. */
double csi_lk_loads_q(const cs_linkage *lk, const double *q, double *g, cs_sparse *h);
/* The charts of the tilted sliding supports (loads.c, cshell/linkage_loads.h design note), around
 * the accepted state: scratch k (0 or 1, nvars) for a plain point, NULL when lk has no chart. */
double *csi_lk_chart_scratch(const cs_linkage *lk, int k);
/* q = the plain point of chart point x (x and q may alias). */
void csi_lk_chart_to_plain(const cs_linkage *lk, const double *x, double *q);
/* x = the chart point of plain point q (x and q may alias). */
void csi_lk_chart_from_plain(const cs_linkage *lk, const double *q, double *x);
/* g ← Tᵀ g: a plain gradient into the charts' variables (in place). */
void csi_lk_chart_gradient(const cs_linkage *lk, double *g);
/* v ← T v: a step in the charts' variables into a plain one (in place). */
void csi_lk_chart_vector(const cs_linkage *lk, double *v);
/* h ← Tᵀ h T in place (h: the linkage's pattern). */
void csi_lk_chart_hessian(const cs_linkage *lk, cs_sparse *h);
/* Free the cables and null the pointer (cables.c). */
void csi_lk_cables_destroy(csi_lk_cables **c);
/* The cables' energy at q; adds the gradient into g and the Hessian into h when non-NULL. */
double csi_lk_cables_q(const cs_linkage *lk, const double *q, double *g, cs_sparse *h);
/* The Hessian pattern pairs between the two ends of every cable on the linkage (into rows, cols
 * when not NULL); returns their number. */
int64_t csi_lk_cables_pairs(const cs_linkage *lk, int64_t *rows, int64_t *cols);
/* Doubles the cables add to a snapshot (the shortening: 1 with cables, else 0). */
int64_t csi_lk_cables_snapshot_size(const cs_linkage *lk);
/* The shortening's storage (NULL without cables), for the snapshots. */
double *csi_lk_cables_shortening_slot(cs_linkage *lk);
/* Attraction energy at q; adds its gradient into g and its Hessian into h when non-NULL. */
double csi_lk_attraction(const cs_linkage *lk, const double *q, double *g, cs_sparse *h);

/* Expansion of the plain variable i into current-mode variables: i = Σ_r c[r] q[idx[r]].
 * Returns the number of terms (1 to 3). */
int csi_lk_expand(const cs_linkage *lk, int64_t i, int64_t idx[3], double c[3]);
/* Plain-variable state from a current-mode state (into out, nvars). */
void csi_lk_to_plain(const cs_linkage *lk, const double *q, double *out);
/* Current-mode state from a plain-variable state. */
void csi_lk_from_plain(const cs_linkage *lk, const double *qp, double *q);
/* Full rod state of segment s at the plain state qp; false when degenerate. */
bool csi_lk_place(const cs_linkage *lk, const double *qp, int64_t s, double *x);
/* Doubles needed to save the accepted state with its frames (joint frames, rod reference-frame
 * sources and reference twists, joint-edge branch references): restoring it undoes every
 * accept since, exactly (cs_linkage_set_state on an old q would re-transport the frames). */
int64_t csi_lk_snapshot_size(const cs_linkage *lk);
/* Save into buf (csi_lk_snapshot_size doubles). */
void csi_lk_snapshot_save(const cs_linkage *lk, double *buf);
/* Restore from buf; q (nvars) receives the saved accepted state. */
void csi_lk_snapshot_restore(cs_linkage *lk, const double *buf, double *q);
/* The accepted state q1 (lk's current chart) and a path tangent dq1 there, in the chart of the
 * earlier accepted state saved in buf0 (csi_lk_snapshot_save): q1c and dq1c (nvars each) have
 * every joint's ω and every free material angle θ relative to buf0's joint frames and rod
 * reference-frame sources, so that buf0's linkage evaluates q1c as q1 (a deployment's Hermite
 * interpolation between two accepted states, include/cshell/deploy.h note "Outputs"). Uses the
 * linkage's plain-state scratch. */
void csi_lk_chart_rebase(cs_linkage *lk, const double *buf0, const double *q1, const double *dq1, double *q1c,
                         double *dq1c);
/* CS_ERR_INVALID unless q is an accepted state (every ω = 0), where the derivatives are exact. */
cs_status csi_lk_check_accepted(const cs_linkage *lk, const double *q, cs_error *err);
/* gp += the rod-space vector v (sg->nx entries, e.g. a rod gradient) of segment sg pulled back to
 * plain variables: free entries directly, joint-controlled ones through the transposed joint-map
 * Jacobians J (NULL: computed at lk->qp, which must hold the plain state). */
void csi_lk_pull_back(const cs_linkage *lk, const csi_lk_segment *sg, double (*J)[CS_JOINT_END_NX][CS_JV_N],
                      const double *v, double *gp);
/* The joint map of segment sg's end k at lk->qp (the plain state, ω = 0): the rod-variable indices
 * of its 7 controlled variables and their Jacobian J[r][u] = ∂x_r/∂v_u; false for a free end. */
bool csi_lk_end_map(const cs_linkage *lk, const csi_lk_segment *sg, int k, int64_t idx[CS_JOINT_END_NX],
                    double J[CS_JOINT_END_NX][CS_JV_N]);
/* dx = (∂x/∂q) dqp: the rod-space change of segment sg for a plain-variable change dqp (joint maps
 * linearized at lk->qp, ω = 0). */
void csi_lk_push_forward(const cs_linkage *lk, const csi_lk_segment *sg, const double *dqp, double *dx);
/* Place every segment at the accepted q (plain state into lk->qp; CS_ERR_INVALID unless accepted,
 * CS_ERR_NUMERIC for a degenerate joint edge), for csi_lk_mixed_jvp_placed. */
cs_status csi_lk_place_all(cs_linkage *lk, const double *q, cs_error *err);
/* out_q = (∂²E/∂q∂p) dp at the state placed by csi_lk_place_all (cs_linkage_mixed_jvp without the
 * placement: the rest-length solve's columns share one); segments whose slice of dp is zero are
 * skipped, as their part is exactly zero. */
void csi_lk_mixed_jvp_placed(cs_linkage *lk, const double *dp, double *out_q);
/* The rest-length solve's reduced Hessian ∇²f (ns x ns, column-major into H) at the held
 * equilibrium reached from the linkage's state by Newton with nd (straight rest state; the linkage
 * is left there); for tests of the exact derivatives. */
cs_status csi_lk_rest_length_hessian(cs_linkage *lk, const cs_newton_def *nd, double *H, cs_error *err);
/* g = Aᵀ gp: a gradient in the current variables from its plain accumulation. */
void csi_lk_gradient_from_plain(const cs_linkage *lk, const double *gp, double *g);
/* Straight rest state (rest_length.c): the rest lengths of segment s for segment lengths L (ns):
 * joint edges L_c / (N − 1 + ½ f_c) of their controlling segment c (f_c its free ends), the other
 * edges sharing the rest evenly (N entries). */
void csi_lk_straight_lengths(const cs_linkage *lk, const double *L, int64_t s, double *lbar);
/* gL += Mᵀ gl: the transpose of that linear map, gl holding ∂/∂l̄ of every segment (N each). */
void csi_lk_straight_lengths_vjp(const cs_linkage *lk, const double *gl, double *gL);
/* Apply the straight rest state for segment lengths L: rest lengths from the map, zero rest
 * curvature and twist, section scales kept. CS_ERR_INVALID (naming the segment) when an edge
 * would not have a positive rest length. */
cs_status csi_lk_set_straight_rest(cs_linkage *lk, const double *L, cs_error *err);
/* Threads of the team that assembles lk's energy, gradient and Hessian now (linkage_model.c). */
int csi_lk_team(const cs_linkage *lk);
/* Build the Hessian pattern and the per-segment assembly tables (after topology is set). */
cs_status csi_lk_build_pattern(cs_linkage *lk, cs_error *err);
/* Rebuild the pattern and the positions into it (after the cables changed; the tables stay). */
cs_status csi_lk_rebuild_pattern(cs_linkage *lk, cs_error *err);

#endif
