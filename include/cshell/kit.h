/* cshell — the kit of parts (thesis chapter 5, Appendix B; docs/kit.md): rationalized C-shells
 * made of straight beams joined at rigid corners, and the projection of their element parameters
 * onto a small set of parts.
 *
 * Design note (rationalized C-shells, thesis §5.6 "C-shells"). Every curved beam of a design
 * becomes a chain of straight linear elements joined at rigid corners, with exactly one corner
 * between two neighbouring joints of a rod; each linear element passes straight through one
 * rotational joint. The element parameters q̃ are
 *   - linear elements, one per (rod, joint): the lengths corner→joint and joint→corner along the
 *     rod's direction (a rod that ends at the joint gives an end element with one length; a free
 *     rod end counts as the element's far end, so the piece joint→free end is one of its lengths;
 *     a closed rod has no end: its first joint is a linear element between its last and first
 *     segments);
 *   - angular elements, one per segment between two joints: the signed turning angle θ ∈ (−π, π)
 *     of the rod at the corner (about the joint normal +z of the flat layout).
 * q̃ = [every linear element's lengths, in element order | every corner angle].
 *
 * Initial q̃ (cs_kit_rational_create): the corner between joints a and b sits where the tangent
 * lines of the curve at a and b meet (the rod's tangent at a joint: second-order one-sided
 * differences of its rest polylines, averaged over the two segments there), so that each element
 * keeps the curve's direction through its joint and the chain of lengths and angles reproduces
 * the joints exactly: a design whose every corner is found this way is rationalized stress-free.
 * Where the lines do not meet ahead of both joints (nearly parallel tangents, an inflection), the
 * corner is the point nearest, in the least-squares sense, to both tangent lines and to the
 * segment's mid-arc point (the mid-arc point itself on a straight segment), and the elements
 * cannot follow the curve's direction at both joints: such corners are counted
 * (cs_kit_rational_fallbacks) and the assembly is pre-stressed there unless they are straight.
 *
 * Simulation (thesis eq. 5.1, 5.10–5.11). Each segment stays one discrete elastic rod of the
 * linkage (cshell/linkage.h) with N edges, its rest quantities r(q̃): the joint edges keep the
 * rest lengths the linkage gave them on the initial layout (constants, so r is affine in the
 * lengths); a vertex sits exactly on the corner, n1 inner edges share the piece joint→corner and
 * N − 2 − n1 the piece corner→joint (n1 fixed at creation in proportion to the initial pieces);
 * the rest curvature is zero except at the corner vertex, κ̄ = (2 tan(θ/2), 0) (the turning angle
 * θ about d2 = +z); rest twist 0 and section scale 1. The thesis fixes the corner's turning angle
 * as a Dirichlet condition; the rod's vertices are its variables, not its turning angles, so the
 * corner is made rigid instead by multiplying the bending and twisting stiffness of the two edges
 * at the corner vertex by corner_stiffness (a stiff corner bracket spanning the two edges; the
 * default 1e3 keeps every corner of the deployed annulus example within 2.6e-5 rad of |θ|, and
 * the Newton solves converge as without it). The rest equilibrium x_r of the assembly (no longer
 * stress-free once q̃ is not the initial one) is solved with the average opening angle held at the
 * layout's; the deployed x_d then follows by cs_linkage_deploy on the same linkage.
 *
 * Design note (projection, thesis §5.5, eq. 5.5–5.9, Appendix B.3). Parts are per kind: linear
 * parts (two lengths, usable mirrored), end parts (one length) and angular parts (one unsigned
 * angle θ_p ∈ [0, π], usable mirrored). The projection energies are
 *   linear:  ρ = min(‖l_p − l_q‖², ‖flip(l_p) − l_q‖²) / (2 l_ρ²),   end: ρ = (l_p − l_q)² / (2 l_ρ²),
 *   angular: ρ = ½ (θ_p − |θ_q|)²,
 * l_ρ the median of the element lengths. (The thesis prints 1/(2 l_ρ); dividing by l_ρ² makes ρ
 * non-dimensional, as §5.5 asks of it.) With every linear part kept sorted (a ≤ b), the better of
 * the two orientations of an element is its sorted form, so each element is mapped once to a
 * canonical point y_j (its sorted lengths / l_ρ, its length / l_ρ, or |θ|), the mirroring recorded
 * per element, and ρ = ½ ‖P_c(j) − y_j‖² in those units: the alternating updates of eq. 5.7–5.8
 * are k-means on the y_j, the part update the mean of its elements (sorted, since a mean of sorted
 * pairs is sorted). P = Σ_kinds (w_c / n_kind) Σ_j ρ_j. Initialization k-means++ style (thesis
 * §5.5): the first part at an element drawn uniformly, each next one at an element drawn with
 * probability proportional to its squared distance to the nearest part so far (2ρ), from a
 * seeded generator. At a fixed assignment and orientation the parts are the means, so
 * ∂P/∂y_j = (w_c / n_kind)(y_j − P_c(j)) (the parts' own variation vanishes at their optimum).
 * A part keeps its value when it loses all its elements. */
#ifndef CSHELL_KIT_H
#define CSHELL_KIT_H

#include "cshell/base.h"
#include "cshell/deploy.h"
#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "cshell/optimizer.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Kinds of elements and parts. */
typedef enum cs_kit_kind {
    CS_KIT_LINEAR = 0,  /* two lengths (m), mirrorable */
    CS_KIT_END = 1,     /* one length (m): a rod ending at its joint */
    CS_KIT_ANGULAR = 2, /* one signed corner angle (rad); parts unsigned */
    CS_KIT_NKINDS = 3
} cs_kit_kind;

/* One element of q̃. */
typedef struct cs_kit_element {
    cs_kit_kind kind;
    int64_t var;     /* index of its first parameter in q̃ (two consecutive for CS_KIT_LINEAR) */
    int64_t rod;     /* rod of the element */
    int64_t joint;   /* linear and end elements: their rotational joint; angular: -1 */
    int64_t segment; /* angular elements: the segment of the corner; linear and end: -1 */
} cs_kit_element;

/* Number of parameters of an element of this kind (2 for linear, else 1). */
int cs_kit_kind_size(cs_kit_kind kind);

/* ---------------------------------------------------------------------------------- */
/* Rationalized C-shells. */

/* How to rationalize. */
typedef struct cs_kit_rational_def {
    double corner_stiffness; /* factor on the bending and twisting stiffness of the two edges at each
                                corner vertex (>= 1); default 1e3 (design note) */
    cs_newton_def newton;    /* the rest equilibrium solve; default cs_newton_def_default() with 200
                                iterations (its gtol_abs raised to 1e-11 Y V0 / Σ l̄, the linkage's force
                                scale, so that an assembly already at rest stops at once) */
} cs_kit_rational_def;

/* Defaults (documented per field above). */
cs_kit_rational_def cs_kit_rational_def_default(void);

typedef struct cs_kit_rational cs_kit_rational;

/* Rationalize the flat linkage definition of a design (cs_design_to_linkage_def, or a design
 * file's cs_linkage_file_def: segments in rod order with their rest polylines in the plane z = 0,
 * average-angle mode) and build its linkage at the initial q̃ (design note), its state the
 * rationalized layout (not yet an equilibrium where corners fell back). CS_ERR_INVALID for a layout
 * off the plane, a piece shorter than half its joint edge or a bad def. */
cs_kit_rational *cs_kit_rational_create(const cs_linkage_def *flat, const cs_kit_rational_def *def, cs_error *err);
/* Free and null. */
void cs_kit_rational_destroy(cs_kit_rational **r);

/* Size of q̃; the initial q̃ (owned by r); the elements (owned by r, in q̃ order). */
int64_t cs_kit_rational_nvars(const cs_kit_rational *r);
const double *cs_kit_rational_q0(const cs_kit_rational *r);
int64_t cs_kit_rational_nelements(const cs_kit_rational *r);
const cs_kit_element *cs_kit_rational_elements(const cs_kit_rational *r);
/* Corners placed by the least-squares compromise because the tangent lines did not meet ahead of
 * both joints (design note). */
int64_t cs_kit_rational_fallbacks(const cs_kit_rational *r);
/* The linkage (owned by r): rest parameters r(q̃) after cs_kit_rational_set. */
cs_linkage *cs_kit_rational_linkage(cs_kit_rational *r);
/* Corner position of segment seg in the initial layout (xy, m), or false when seg has no corner. */
bool cs_kit_rational_corner(const cs_kit_rational *r, int64_t seg, double xy[2]);

/* The linkage's rest parameters at q̃ (cs_linkage_nparams entries). CS_ERR_INVALID naming the
 * element for a non-finite entry, a piece not longer than half its joint edge, or |θ| >= π. */
cs_status cs_kit_rational_rest_params(const cs_kit_rational *r, const double *qt, double *p, cs_error *err);
/* gq = (∂p/∂q̃)ᵀ w at q̃ (w: cs_linkage_nparams entries; gq overwritten, nvars entries). */
void cs_kit_rational_rest_vjp(const cs_kit_rational *r, const double *qt, const double *w, double *gq);
/* Set the linkage's rest parameters to r(q̃) (its state unchanged). */
cs_status cs_kit_rational_set(cs_kit_rational *r, const double *qt, cs_error *err);
/* The rest (assembly) equilibrium x_r of the linkage's current rest parameters from its current
 * state (thesis eq. 5.10), the average opening angle held where the state has it (the layout's, for
 * the assembly: a lattice whose opening is a mechanism has no unique rest state with it free);
 * the linkage is left at x_r. Newton's status (rep may be NULL). */
cs_status cs_kit_rational_rest_solve(cs_kit_rational *r, cs_newton_report *rep, cs_error *err);
/* Unsigned turning angle (rad) of the rod at the corner vertex of segment seg in the linkage's
 * current state, to compare with |θ|: how far the corner has bent. NAN when seg has no corner. */
double cs_kit_rational_corner_angle(cs_kit_rational *r, int64_t seg);

/* ---------------------------------------------------------------------------------- */
/* Projection onto parts. */

/* How to project. */
typedef struct cs_kit_projection_def {
    int64_t nparts[CS_KIT_NKINDS]; /* parts per kind (>= 1 where the kind has elements); default 4, 2, 3 */
    double weight;                 /* w_c >= 0 (0: P vanishes, the assignment is still computed); default 1 */
    double length_scale;           /* l_ρ (m); default 0 = the median of the linear and end lengths */
    uint64_t seed;                 /* of the k-means++ draws; default 1 */
    int max_iterations;            /* alternating rounds (assignment + update); default 100 */
    bool fixed_parts;              /* the parts are an existing kit's (thesis §5.8), given by
                                      cs_kit_projection_set_values before the first solve (length_scale
                                      > 0 required): solves and refinements only assign, never update
                                      them, and cs_kit_projection_fixed is P at those parts; default false */
} cs_kit_projection_def;

/* Defaults (documented per field above). */
cs_kit_projection_def cs_kit_projection_def_default(void);

typedef struct cs_kit_projection cs_kit_projection;

/* A projection of the elements (copied; vars index q̃ of nvars entries, e.g. several designs'
 * q̃ one after another with their elements' vars offset). CS_ERR_INVALID for an element outside
 * q̃, a kind with elements but no parts, or a bad def. */
cs_kit_projection *cs_kit_projection_create(int64_t nvars, int64_t nelements, const cs_kit_element *elements,
                                            const cs_kit_projection_def *def, cs_error *err);
/* Free and null. */
void cs_kit_projection_destroy(cs_kit_projection **pr);
/* P(q̃) (eq. 5.6): the length scale (when the def's is 0) from q̃, k-means++ initialization, then the
 * alternating updates until no assignment changes or max_iterations; parts, assignment and
 * orientation are kept. With fixed_parts, no initialization and no update: every element on its
 * nearest part (the kit's). CS_ERR_INVALID for a non-finite q̃ or non-positive lengths, or fixed
 * parts not yet given; CS_NOT_CONVERGED (P still valid) when the rounds run out. */
cs_status cs_kit_projection_solve(cs_kit_projection *pr, const double *qt, double *P, cs_error *err);
/* P̃ at the kept assignment and orientation with the parts updated to their means at q̃ (eq. 5.8),
 * and when grad is not NULL ∂P/∂q̃ there (nvars entries, overwritten). */
cs_status cs_kit_projection_fixed(cs_kit_projection *pr, const double *qt, double *P, double *grad, cs_error *err);
/* Replace the assignment (nelements part indices within each element's kind); orientations are
 * taken from q̃ (the sorted form of each element). */
cs_status cs_kit_projection_set_assignment(cs_kit_projection *pr, const double *qt, const int64_t *assign,
                                           cs_error *err);
/* The parts of a kind (nparts × size values: lengths in m, angles in rad; owned by pr). */
const double *cs_kit_projection_parts(const cs_kit_projection *pr, cs_kit_kind kind);
/* Part of every element (nelements, index within its kind) and whether it uses the part mirrored
 * (linear: lengths reversed; angular: negative angle). Owned by pr. */
const int64_t *cs_kit_projection_assignment(const cs_kit_projection *pr);
const bool *cs_kit_projection_mirrored(const cs_kit_projection *pr);
/* The length scale l_ρ in use (m). */
double cs_kit_projection_length_scale(const cs_kit_projection *pr);
/* Its weight w_c. */
double cs_kit_projection_weight(const cs_kit_projection *pr);
/* Sets w_c (>= 0, finite); the assignment and parts stay (they do not depend on w_c). */
void cs_kit_projection_set_weight(cs_kit_projection *pr, double weight);
/* Parts of a kind (the def's nparts). */
int64_t cs_kit_projection_nparts(const cs_kit_projection *pr, cs_kit_kind kind);
/* P̃ after each half-step (initialization, then every assignment and every update) of the last
 * solve (owned by pr; *n entries). */
const double *cs_kit_projection_history(const cs_kit_projection *pr, int64_t *n);
/* q̃ with every element replaced by its assigned part (mirrored as used): the design realised by
 * the kit (out: nvars entries; entries outside the elements copied from qt). */
void cs_kit_projection_apply(const cs_kit_projection *pr, const double *qt, double *out);
/* Re-run the alternating updates at q̃ from the kept assignment (no new initialization; orientations
 * re-taken from q̃), for the assignment between optimization iterations (cs_kit_opt); *changed (may
 * be NULL) counts the assignments and orientations that changed. Returns like
 * cs_kit_projection_solve. */
cs_status cs_kit_projection_refine(cs_kit_projection *pr, const double *qt, double *P, int64_t *changed,
                                   cs_error *err);
/* Number of part values: every kind's parts × their size, linear parts first, then end, then angular
 * (the layout of the part vector v below). */
int64_t cs_kit_projection_nvalues(const cs_kit_projection *pr);
/* The parts as one vector v (m and rad). */
void cs_kit_projection_values(const cs_kit_projection *pr, double *v);
/* Replace the parts by v (the assignment and orientations kept); CS_ERR_INVALID for a non-finite
 * value or a non-positive length, or before the first solve. */
cs_status cs_kit_projection_set_values(cs_kit_projection *pr, const double *v, cs_error *err);
/* cs_kit_projection_apply with the parts v instead of the kept ones (thesis eq. 5.13: the elements'
 * parameters as functions of the parts at a fixed assignment). */
void cs_kit_projection_realize(const cs_kit_projection *pr, const double *v, const double *qt, double *out);
/* gv = (∂out/∂v)ᵀ g of cs_kit_projection_realize (g: nvars entries; gv overwritten, nvalues entries):
 * every element's gradient summed into its part, mirrored back where it uses the part mirrored. */
void cs_kit_projection_realize_vjp(const cs_kit_projection *pr, const double *g, double *gv);

/* ---------------------------------------------------------------------------------- */
/* Kit optimization (thesis §5.7, eq. 5.10–5.13, Appendix B.1–B.2; docs/kit.md).
 *
 * Design note (design preservation energy, eq. 5.10). For one rationalized design at q̃, x_r is its
 * rest (assembly) equilibrium and x_d its deployed equilibrium at the same rest quantities r(q̃),
 * ᾱ held at the deployed angle:
 *   F(q̃) = (E(x_r) + E(x_d)) / E0 + w_T T(x_d),   T = (1 / (2 n_j l0²)) Σ_j ‖x_j − x̂_j‖²,
 * x̂_j the original (curved) design's deployed joints, l0 their bounding-box diagonal, E0 the
 * deployed energy of the rationalized design at its initial q̃. Both terms are scale-free as
 * Appendix B.2 asks (E ∝ Y V0, so E/E0 = (E/Y V0)/(E0/Y V0); T by the squared diagonal), and E0
 * puts the energy term at 1 at the start, as `cshell optimize` does (docs/optimize.md).
 * Adjoint (Appendix B.1). Both equilibria solve ∇_f E(x, r(q̃)) = 0 over the same free variables,
 * their fixed ones (the pin, ᾱ) constants, so each is a function of r alone (x_d does not depend on
 * x_r, which only chose its branch through the warm start) and
 *   dF/dr = Σ_{s = r, d} [ ∂F/∂r|_{x_s} − λ_sᵀ ∂²E/∂x_f∂r (x_s) ],   H_s λ_s = ∂F/∂x_f (x_s),
 * with H_s the reduced Hessian each solve factored; at x_r, ∂F/∂x_f = ∇_f E/E0 is the solve's
 * residual, so λ_r is of the order of the tolerance (computed all the same). Then
 * dF/dq̃ = (∂r/∂q̃)ᵀ dF/dr (cs_kit_rational_rest_vjp): the lengths through the edges' rest lengths,
 * the rigid corners' angles through the corner's rest curvature κ̄ = 2 tan(θ/2) (a corner's angle is
 * a rest quantity here, design note above, where the thesis fixes it as a Dirichlet value).
 * Warm starts: each evaluation starts from the last successful evaluation's x_r and x_d, or while
 * cs_kit_preserve_follow is off from the last accepted ones (cs_kit_preserve_accept: the stages
 * accept their iterates only, since a rejected trial point's equilibrium may lie on another branch;
 * never accepting, every evaluation is a full solve from the same states, for finite differences);
 * a failed or unstable solve changes no warm start. A q̃ whose equilibria a solve from the warm
 * start does not reach (the stiff corners' slow Newton, docs/kit.md "Known limitation") is reached
 * by continuation: solves along the straight line from the warm start's q̃, the step halved after a
 * failure down to 1/16 of the way and doubled after a success, each from the last one's states. */

/* How to measure design preservation. */
typedef struct cs_kit_preserve_def {
    double w_target;      /* w_T; default 1e4 (a 1 % rms deviation of the diagonal costs 0.5, half the
                             start's energy term) */
    cs_deploy_def deploy; /* the start deployment from x_r (target_angle required, in (0, π)); default
                             cs_deploy_def_default() */
} cs_kit_preserve_def;

/* Defaults (documented per field above). */
cs_kit_preserve_def cs_kit_preserve_def_default(void);

/* What one evaluation measured. */
typedef struct cs_kit_preserve_eval {
    double F;              /* energy_term + target_term */
    double energy_term;    /* (E(x_r) + E(x_d)) / E0 */
    double target_term;    /* w_T T */
    double rest_energy;    /* E(x_r) (J); an orthogonal grid: E(x*), its one equilibrium */
    double energy;         /* E(x_d) (J); an orthogonal grid: E(x*) */
    double deviation;      /* rms joint distance to the target over l0, √(2T) */
    int newton_iterations; /* of both solves */
} cs_kit_preserve_eval;

typedef struct cs_kit_preserve cs_kit_preserve;

/* F of rationalized design r (borrowed; its linkage at the layout, as created) against target (3 n_j
 * deployed joint positions, copied): solves x_r at r's initial q̃, deploys it as def says to x_d,
 * sets E0 and l0. CS_ERR_INVALID for a start without energy or a target of no extent; the solves'
 * statuses. */
cs_kit_preserve *cs_kit_preserve_create(cs_kit_rational *r, const double *target, const cs_kit_preserve_def *def,
                                        cs_error *err);
/* Free and null. */
void cs_kit_preserve_destroy(cs_kit_preserve **pv);
/* F at q̃ (r's nvars entries), ev (may be NULL) its terms, and when grad is not NULL dF/dq̃ (nvars
 * entries, overwritten) by the adjoint (design note). CS_NOT_CONVERGED (nothing kept) when a solve
 * fails or ends unstable; CS_ERR_INVALID for a q̃ the rationalization refuses. */
cs_status cs_kit_preserve_evaluate(cs_kit_preserve *pv, const double *qt, cs_kit_preserve_eval *ev, double *grad,
                                   cs_error *err);
/* Evaluate at q̃ from the warm start's q̃ in steps along the straight line between them, halved after a
 * failed solve (down to 1/64 of it) and doubled after a success, so that the warm starts follow the
 * equilibria to q̃ (needs follow on); *steps (may be NULL) counts the evaluations. The last
 * evaluation's status. */
cs_status cs_kit_preserve_reach(cs_kit_preserve *pv, const double *qt, int *steps, cs_error *err);
/* Whether each successful evaluation becomes the warm start of the next (default); while off, every
 * evaluation starts from the same (the last accepted one), changing nothing. */
void cs_kit_preserve_follow(cs_kit_preserve *pv, bool follow);
/* E0 (J), l0 (m) and the rationalized design. */
double cs_kit_preserve_energy0(const cs_kit_preserve *pv);
double cs_kit_preserve_length(const cs_kit_preserve *pv);
cs_kit_rational *cs_kit_preserve_rational(const cs_kit_preserve *pv);
/* Make the last successful evaluation's equilibria the warm start (what following does after each). */
void cs_kit_preserve_accept(cs_kit_preserve *pv);
/* Equilibrium solves (rest and deployed Newton solves, continuation steps included) since creation and
 * their wall time in s (either may be NULL). */
void cs_kit_preserve_solve_stats(const cs_kit_preserve *pv, int64_t *solves, double *seconds);
/* Branch switches so far: equilibria that converged on a saddle (a buckling assembly) and were
 * followed onto the stable branch beside it (lowest mode of the reduced Hessian, both sides). */
int64_t cs_kit_preserve_branch_switches(const cs_kit_preserve *pv);
/* Put the linkage at the warm start's rest parameters and x_r (deployed false) or x_d (true). */
cs_status cs_kit_preserve_restore(cs_kit_preserve *pv, bool deployed, cs_error *err);

/* Design note (structure families, docs/kit.md "Structure families"). The stages are generic over
 * the structure family of a design: they see it only through the interface below, its elements and
 * q̃ (its rationalization), its preservation energy F with the gradient, and its warm start, which
 * the stages accept at their iterates, let follow each evaluation or not, and share between
 * processes as numbers. Rationalized C-shells (cs_kit_preserve_design: rest and deployed
 * equilibria) and orthogonal grids (cs_kit_ortho_design, cshell/kit_ortho.h: one equilibrium near
 * the surface) implement it; another family (umbrella meshes, thesis §5.6) slots in the same way.
 * The designs of one kit may be of different families: the projection only sees their elements. */

/* How the stages drive a design of one family (self: the family's object). */
typedef struct cs_kit_family {
    const char *name; /* e.g. "C-shell", "orthogonal grid" */
    /* the rationalization: q̃, its elements (projection, bounds) and the shortest piece */
    cs_kit_rational *(*rational)(void *self);
    /* F at q̃ (ev may be NULL; grad NULL or nvars entries) from the warm start, as
     * cs_kit_preserve_evaluate; while following, a successful evaluation becomes the warm start */
    cs_status (*evaluate)(void *self, const double *qt, cs_kit_preserve_eval *ev, double *grad, cs_error *err);
    /* make the last successful evaluation the warm start */
    void (*accept)(void *self);
    /* whether evaluations move the warm start, and setting it */
    bool (*following)(const void *self);
    void (*follow)(void *self, bool on);
    /* the warm start's q̃ (nvars entries, owned by self) */
    const double *(*warm_q)(const void *self);
    /* the warm start as numbers (its q̃ first), to share between processes: their count, a copy, and
     * setting them (the last successful evaluation becomes the same state) */
    int64_t (*warm_size)(const void *self);
    void (*warm_get)(const void *self, double *values);
    cs_status (*warm_set)(void *self, const double *values, cs_error *err);
    /* the linkage put at the warm start's rest parameters and its first equilibrium */
    cs_status (*restore)(void *self, cs_error *err);
    /* equilibrium solves since creation and their wall time in s (either may be NULL) */
    void (*solve_stats)(const void *self, int64_t *solves, double *seconds);
} cs_kit_family;

/* A design of some family. */
typedef struct cs_kit_design {
    const cs_kit_family *family;
    void *self;
} cs_kit_design;

/* A C-shell's preservation energy (borrowed) as a design of the stages. */
cs_kit_design cs_kit_preserve_design(cs_kit_preserve *pv);
/* Evaluate d at q̃ from its warm start's q̃ in steps along the straight line between them, as
 * cs_kit_preserve_reach (following required; steps may be NULL). */
cs_status cs_kit_design_reach(cs_kit_design d, const double *qt, int *steps, cs_error *err);
/* cs_kit_design_reach in at least min_steps (>= 1) equal steps, each halved where it fails: a gradual
 * path that keeps each equilibrium on the branch of the last; the last step ends at q̃ exactly. */
cs_status cs_kit_design_reach_in(cs_kit_design d, const double *qt, int min_steps, int *steps, cs_error *err);

/* Design note (the two stages, eq. 5.12–5.13). Stage 1 minimizes
 *   J(q̃) = Σ_designs F(q̃) + P̃(q̃)   (P̃ with the projection's weight w_c as w_P)
 * over every design's q̃ (concatenated in design order, the projection built on the same
 * concatenation) within bounds shared by each kind (Appendix B.3): lengths in [l_lo, l_hi], angles
 * in [−θ_hi, θ_hi]; defaults l_lo = min(l_min, max(l_min / 2, 1.05 × the largest half joint edge)),
 * l_hi = 2 l_max, θ_hi = min(0.95 π, 2 max|θ| + 0.1) over the start's elements. The optimizer
 * (cs_opt_minimize, Newton–CG on its L-BFGS model, bounds by projection) sees q̃ in units of l_ρ
 * (lengths) and radians, and P̃ at a fixed assignment, a smooth function with the gradient of
 * cs_kit_projection_fixed. The assignment is re-computed between iterations (at every accepted
 * iterate, cs_kit_projection_refine from the kept one); when it changes, the run restarts from that
 * iterate: the optimizer's stored objective and its L-BFGS pairs belong to the old assignment, and
 * re-assigning within an evaluation would make J jump between trial points of one step. Stage 2
 * fixes the assignment and orientations and minimizes Σ_designs F over the part values v
 * (cs_kit_projection_realize: every element its part's, mirrored where assigned mirrored), in the
 * same bounds (angles in [0, θ_hi]); dJ/dv = (∂q̃/∂v)ᵀ dJ/dq̃ (cs_kit_projection_realize_vjp). */

/* The most designs of one kit optimization. */
enum { CS_KIT_OPT_MAX_DESIGNS = 64 };

/* One row of a stage's progress: an accepted iterate (iteration 0: the start). */
typedef struct cs_kit_opt_row {
    int stage;           /* 1 or 2 */
    int64_t iteration;   /* in the stage, over its restarts */
    double J, F, P;      /* objective, Σ F, P̃ (0 in stage 2) at the iterate */
    double step;         /* norm of the step in the optimizer's units (0: rejected) */
    int64_t evaluations; /* of J in the stage */
    int64_t reassigned;  /* stage 1: assignments and orientations changed after this iteration */
    double seconds;      /* since the stage started */
    double weight;       /* stage 1: w_c of the iterate's round (docs/kit.md "Stage 1"); 0 in stage 2 */
} cs_kit_opt_row;

/* Design note (designs at once, docs/kit.md "Running on a cluster"). Inside one evaluation of J the
 * designs are independent (each its own linkage, solver and warm starts), so they are evaluated at
 * once: by threads of this process (each design on one thread at a time, BLAS kept at one thread
 * meanwhile) and by several processes, process p of P evaluating the designs
 * [p nd / P, (p + 1) nd / P). gather gives every process every design's results (status, message,
 * values), and each adds F and places the gradients in design order, so that J, its gradient and
 * so the optimizer's path are bitwise those of one thread in one process; every process runs the
 * same optimizer. Every design is evaluated even when one fails (the first failure in design order
 * is reported), so that the result does not depend on how the designs are shared out. At the end of
 * each stage and after cs_kit_opt_measure every process holds every design's warm starts, unless the
 * designs outside its block are cs_kit_design_elsewhere's: then each process sets up and holds only
 * its own designs, which no other process ever evaluates (cs_kit_parallel's own_designs). */

/* In-place all-gather over the processes: process p's values are buf[displ[p] .. displ[p] + count[p])
 * (p < nprocs); on return every process's are in every buf. */
typedef cs_status (*cs_kit_gather_fn)(void *ctx, double *buf, const int64_t *count, const int64_t *displ,
                                      cs_error *err);

/* How the designs are shared out (design note above). */
typedef struct cs_kit_parallel {
    int threads;             /* designs evaluated at once by this process, >= 1; default 1 */
    int rank, nprocs;        /* this process and their number (e.g. MPI ranks); default 0 of 1 */
    cs_kit_gather_fn gather; /* required with nprocs > 1 (cli/kit_mpi.c: MPI_Allgatherv) */
    void *ctx;
    bool own_designs; /* each process holds only its block's designs (the others cs_kit_design_elsewhere,
                         the same on every process): their warm starts are never shared; default false */
} cs_kit_parallel;

/* Design k's share of the processes: process rank's block of the ndesigns designs is [*first, *end)
 * (contiguous, in design order, sizes differing by at most one; the stages' split). */
void cs_kit_parallel_block(const cs_kit_parallel *par, int ndesigns, int rank, int *first, int *end);
/* A job on design k of cs_kit_parallel_designs, writing its numbers into values. */
typedef cs_status (*cs_kit_design_fn)(void *ctx, int k, double *values, cs_error *err);
/* The buffer of cs_kit_parallel_designs for ndesigns designs of size[k] numbers each: off (ndesigns
 * + 1 entries) set, the buffer's length returned (each design's block holds its status and message
 * ahead of its numbers). */
int64_t cs_kit_parallel_layout(int ndesigns, const int64_t *size, int64_t *off);
/* Design k's numbers in buf (laid out by cs_kit_parallel_layout). */
double *cs_kit_parallel_values(double *buf, const int64_t *off, int k);
/* fn(ctx, k, values, err) for the designs k of this process's block on its threads at once (as
 * cs_kit_parallel_for), then every design's numbers and status on every process (par->gather);
 * the status and message of the first design in order that did not return CS_OK, the same on every
 * process, or the gather's. */
cs_status cs_kit_parallel_designs(const cs_kit_parallel *par, int ndesigns, cs_kit_design_fn fn, void *ctx, double *buf,
                                  const int64_t *off, cs_error *err);
/* A design set up by another process (only its rationalization r, borrowed, on this one): the stages
 * use it for its share of q̃, its elements and the bounds, and never evaluate it. Given (with
 * own_designs) for exactly the designs outside this process's block, each process sets up and
 * evaluates only its own, and their warm starts are never shared (docs/kit.md "Running on a
 * cluster"). */
cs_kit_design cs_kit_design_elsewhere(cs_kit_rational *r);
/* Whether d is cs_kit_design_elsewhere's. */
bool cs_kit_design_is_elsewhere(cs_kit_design d);

/* fn(ctx, k, err) for k = 0 .. n - 1 on up to threads threads of this process (each k on one thread,
 * BLAS and OpenMP at one thread meanwhile; fn must not share mutable state between k); the status
 * and message of the first k in order that did not return CS_OK. For the per-design work around the
 * stages (setting up and rebuilding each design). */
cs_status cs_kit_parallel_for(int threads, int n, cs_status (*fn)(void *ctx, int k, cs_error *err), void *ctx,
                              cs_error *err);

/* Options of the stages. */
typedef struct cs_kit_opt_def {
    cs_kit_parallel parallel; /* designs at once; default one thread, one process */
    cs_opt_def optimizer; /* default cs_opt_def_default() with Newton–CG, gtol 1e-7, ftol_rel 1e-7 over 5
                             iterations and radius0 0.05; max_iterations is each stage's argument */
    double length_min, length_max, angle_max; /* bounds (m, m, rad); 0 = the defaults (design note) */
    int weight_rounds;    /* stage 1 as a continuation in w_c (docs/kit.md "Stage 1"): its iterations
                             shared among this many rounds (>= 1), w_c growing between them (and
                             restored after the last); default 1 */
    double weight_growth; /* the factor (>= 1) of w_c from one round to the next; default 10 */
    int snap_steps;       /* the designs are moved to a new q̃ before it is measured or a stage starts
                             there (the snap onto the parts) in at least this many steps
                             (cs_kit_design_reach_in, >= 1); default 8 */
    bool (*on_iteration)(void *ctx, const cs_kit_opt_row *row); /* after each iteration; false stops */
    void *ctx;
} cs_kit_opt_def;

/* Defaults (documented per field above). */
cs_kit_opt_def cs_kit_opt_def_default(void);

typedef struct cs_kit_opt cs_kit_opt;

/* The stages for ndesigns designs of any families (copied; their objects borrowed) and the projection
 * pr (borrowed, solved on their concatenated q̃; its assignment is the start's) at q̃ (copied: the
 * bounds' reference). */
cs_kit_opt *cs_kit_opt_create_designs(int ndesigns, const cs_kit_design *designs, cs_kit_projection *pr,
                                      const double *qt, const cs_kit_opt_def *def, cs_error *err);
/* cs_kit_opt_create_designs for ndesigns C-shells (cs_kit_preserve_design of each). */
cs_kit_opt *cs_kit_opt_create(int ndesigns, cs_kit_preserve *const *designs, cs_kit_projection *pr,
                              const double *qt, const cs_kit_opt_def *def, cs_error *err);
/* Free and null. */
void cs_kit_opt_destroy(cs_kit_opt **o);
/* Size of the concatenated q̃; its bounds and the part values' (lo, hi may be NULL). */
int64_t cs_kit_opt_nvars(const cs_kit_opt *o);
void cs_kit_opt_bounds(const cs_kit_opt *o, double *lo, double *hi);
void cs_kit_opt_value_bounds(const cs_kit_opt *o, double *lo, double *hi);
/* Whether every design's evaluations move its warm start (cs_kit_preserve_follow for C-shells). */
void cs_kit_opt_follow(cs_kit_opt *o, bool follow);
/* Stage 1's J at q̃ with its terms (F, P may be NULL) and gradient (grad may be NULL; nvars entries). */
cs_status cs_kit_opt_stage1_eval(cs_kit_opt *o, const double *qt, double *J, double *F, double *P, double *grad,
                                 cs_error *err);
/* Stage 2's J = Σ F at the part values v, gradient (may be NULL; nvalues entries). */
cs_status cs_kit_opt_stage2_eval(cs_kit_opt *o, const double *v, double *J, double *grad, cs_error *err);
/* Reach q̃ from every design's warm start (cs_kit_design_reach, follow on) and evaluate F there
 * (ev[k] and ok[k] per design: whether both succeeded), the designs at once; every process then
 * holds every design's warm starts. Fails only for a bad gather or out of memory. */
cs_status cs_kit_opt_measure(cs_kit_opt *o, const double *qt, cs_kit_preserve_eval *ev, bool *ok, cs_error *err);
/* Stage 1 from q̃ (in/out: the best iterate) for at most max_iterations iterations; the projection
 * is left refined at the result. Returns like cs_opt_minimize (report may be NULL). */
cs_status cs_kit_opt_stage1(cs_kit_opt *o, double *qt, int64_t max_iterations, cs_opt_report *rep, cs_error *err);
/* Stage 2 from the part values v (in/out); the projection's parts are set to the result. */
cs_status cs_kit_opt_stage2(cs_kit_opt *o, double *values, int64_t max_iterations, cs_opt_report *rep,
                            cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Projection onto an existing kit (thesis §5.8, Fig. 5.13; docs/kit.md "Projection onto an existing
 * kit").
 *
 * Design note. A new design is built from a kit that already exists: the kit's part values are fixed
 * and only the design's elements move. Its elements are first optimized as in stage 1,
 *   J(q̃) = Σ_designs F(q̃) + w_c P(q̃; kit),
 * P the projection energy at the kit's parts (fixed_parts: at a fixed assignment its gradient is
 * (w_c / n_kind)(y_j − P_c(j)) with nothing of the parts' own variation to drop), the assignment
 * (every element on its nearest kit part) recomputed between iterations as stage 1 does; then every
 * element is snapped onto its part, mirrored where assigned mirrored (stage 2 with the parts fixed
 * leaves only this assignment). w_c sets how far the elements are pulled towards the kit before the
 * snap: with w_c = 0 stage 1 minimizes Σ F alone (run to convergence: the unconstrained stage-1
 * optimum, the design relaxed on its own), with a large w_c the elements move towards their parts
 * while F lets the others compensate, so that less is left to the snap. */

/* A projection of the elements (as cs_kit_projection_create) onto the fixed parts of a kit: nparts per
 * kind, their values in the layout of cs_kit_projection_values (m and rad, linear parts sorted),
 * length_scale its l_ρ (> 0), weight w_c >= 0; every element assigned its nearest part at q̃.
 * CS_ERR_INVALID as cs_kit_projection_create (a kind with elements and no parts) or for bad values. */
cs_kit_projection *cs_kit_project_create(int64_t nvars, int64_t nelements, const cs_kit_element *elements,
                                         const int64_t nparts[CS_KIT_NKINDS], const double *values,
                                         double length_scale, double weight, const double *qt, cs_error *err);
/* Whether the projection's parts are fixed (cs_kit_project_create, or the def's fixed_parts). */
bool cs_kit_projection_fixed_parts(const cs_kit_projection *pr);
/* Project the designs of o onto pr's kit (pr: o's projection, with fixed parts): stage 1 from q̃ (in/out:
 * the optimized elements) for at most max_iterations (0: none), then qk (nvars entries) = q̃ with every
 * element replaced by its nearest kit part. The kit's values are never changed. Returns like
 * cs_kit_opt_stage1 (CS_OK without iterations; report may be NULL). */
cs_status cs_kit_project(cs_kit_opt *o, cs_kit_projection *pr, double *qt, double *qk, int64_t max_iterations,
                         cs_opt_report *rep, cs_error *err);

/* ---------------------------------------------------------------------------------- */
/* Reuse of the parts across the designs (thesis §5.7, Fig. 5.15; docs/formats.md "reuse").
 *
 * Design note. Each design uses a set of parts: the linear and end parts of its linear and end
 * elements (its corner angles are left out: a corner is cut into its elements, not a piece of its
 * own). The reuse between designs is the Jaccard index of their sets, |∩| / |∪| (1 when none of
 * them uses a part): 1 when they use the same parts, 0 when they share none. Reported are the pieces
 * to make (every element, angular included), the index of every pair, its mean over the pairs, and
 * per subset size k >= 2 its mean over all subsets of k designs (2^n subsets: up to
 * CS_KIT_REUSE_SUBSET_DESIGNS designs). */

/* The most designs whose subsets are enumerated. */
enum { CS_KIT_REUSE_SUBSET_DESIGNS = 12 };

/* The reuse figures (arrays owned: cs_kit_reuse_free). */
typedef struct cs_kit_reuse {
    int ndesigns;
    int64_t pieces;      /* elements of all designs, every kind */
    double *pairwise;    /* ndesigns × ndesigns Jaccard indices, row-major (1 on the diagonal) */
    double mean;         /* mean of the indices of the pairs i < j (1 with fewer than two designs) */
    int nsubsets;        /* entries of subset_mean: ndesigns − 1, or 0 beyond CS_KIT_REUSE_SUBSET_DESIGNS */
    double *subset_mean; /* [s]: the mean index over every subset of s + 2 designs */
} cs_kit_reuse;

/* The reuse of pr's parts by ndesigns designs, design i owning the elements el0[i] .. el0[i] + n[i]
 * of pr's elements el (ranges within them, the assignment pr's). CS_ERR_INVALID for ndesigns < 1 or
 * a range outside [0, nelements); CS_ERR_NOMEM. out is zeroed on failure. */
cs_status cs_kit_reuse_compute(const cs_kit_projection *pr, const cs_kit_element *el, int64_t nelements, int ndesigns,
                               const int64_t *el0, const int64_t *n, cs_kit_reuse *out, cs_error *err);
/* Free the arrays and zero r. */
void cs_kit_reuse_free(cs_kit_reuse *r);

#ifdef __cplusplus
}
#endif
#endif
