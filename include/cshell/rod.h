/* cshell — one discrete elastic rod (Bergou et al. 2008, 2010; thesis §2.1).
 *
 * Design note. Variables x = [x_0 .. x_{nv-1} (3 each), θ^0 .. θ^{ne-1}] (ne = nv-1, closed rods nv):
 * vertex positions, then one material-frame angle per edge. Each edge carries a
 * reference frame (t^j, a^j, b^j = t^j × a^j) that is updated by time-parallel
 * transport (Bergou 2010) in cs_rod_update_frames(); the material frame is
 * d1 = cos θ a + sin θ b, d2 = -sin θ a + cos θ b. For fixed stored frames the
 * energy is a genuine function of x; its gradient and Hessian are exact at the
 * point where the frames were last updated (which is where Newton needs them).
 * A closed rod (a ring, cs_rod_def.closed) has one more edge, from the last vertex to vertex 0, and
 * a bending and twisting stencil at every vertex; the stencil at vertex 0 keeps its reference twist
 * continuous in time like the others (Bergou et al. 2008 §4–5), so the numbering's wrap is no seam
 * (docs/equations.md "Closed rods": the total twist, the holonomy and the default rest twist).
 *
 * Rest quantities ("parameters" p, the design variables of later stages), layout:
 *   p = [ l̄^0..l̄^{ne-1} | κ̄_1..κ̄_{ni} (2 each) | m̄_1..m̄_{ni} | s^0..s^{ne-1} ]
 * (ni = nv-2 stencils, closed rods nv) rest lengths, rest material curvatures (integrated, per stencil),
 * rest twists, and per-edge uniform section scales s (EA ∝ s², B, GJ ∝ s⁴, mass ∝ s²).
 *
 * Energies (thesis §2.1; docs/equations.md "Energies"):
 *   E_s = ½ Σ_j EA_j (l^j/l̄^j - 1)² l̄^j
 *   E_b = ½ Σ_i (κ_i - κ̄_i)ᵀ B_i (κ_i - κ̄_i) / ℓ̄_i,  κ_i = ½ (κb_i·(d2^{i-1}+d2^i), -κb_i·(d1^{i-1}+d1^i))
 *   E_t = ½ Σ_i GJ_i (m_i - m̄_i)² / ℓ̄_i,           m_i = θ^i - θ^{i-1} + m_ref,i
 * with B_i, GJ_i the averages of the two adjacent edges and ℓ̄_i = (l̄^{i-1}+l̄^i)/2. */
#ifndef CSHELL_ROD_H
#define CSHELL_ROD_H

#include "cshell/base.h"
#include "cshell/newton.h"
#include "cshell/section.h"
#include "cshell/sparse.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Accepted range of the edge stiffnesses EA, B_uu, B_vv and GJ (N, N m²): gradients are
 * stiffnesses times strains and the Newton solver squares them, so stiffnesses stay far inside
 * the range of double (a steel beam of 1 m² has E I of about 2e10 N m²). */
#define CS_ROD_STIFFNESS_MIN 1e-100
#define CS_ROD_STIFFNESS_MAX 1e100

/* Stiffness and mass of one edge (for section scale s = 1). */
typedef struct cs_rod_edge_props {
    double EA;   /* stretching stiffness E·A (N) */
    double B[3]; /* bending stiffness E·(I_uu, I_uv, I_vv) (N m²), u along d1, v along d2 */
    double GJ;   /* twisting stiffness G·J (N m²) */
    double rhoA; /* mass per unit length ρ·A (kg/m), for gravity */
} cs_rod_edge_props;

/* The properties of an edge of a section (its properties sp) in a material of Young's modulus E
 * (Pa), shear modulus G (Pa) and density (kg/m³): EA = E A, B = E (I_uu, I_uv, I_vv), GJ = G J,
 * ρA (thesis §2.1; u along d1, v along d2). */
cs_rod_edge_props cs_rod_edge_props_from_section(const cs_section_props *sp, double E, double G, double density);

/* How to build a rod. A closed rod (a ring without a seam, docs/equations.md "Closed rods") has
 * ne = nv edges, edge nv−1 joining vertex nv−1 to vertex 0, and bending and twisting at all nv
 * vertices; its stencils are numbered 1..nv, stencil nv being the one at vertex 0 (the seam of
 * the numbering, not of the rod): every per-interior-vertex array below and in the parameters
 * then has nv entries, vertex v at v − 1 for v >= 1 and vertex 0 last. */
typedef struct cs_rod_def {
    int64_t nv;                     /* number of vertices (>= 2; closed: >= 3) */
    bool closed;                    /* a ring: an edge from the last vertex back to the first */
    const double *rest_points;      /* 3*nv rest polyline (zero-energy shape); copied */
    const double *rest_d2;          /* optional 3-vector: direction of d2 on the first rest edge
                                       (projected normal to it); NULL = plane normal of a planar
                                       polyline, else any normal */
    const double *rest_twist;       /* optional rest twists m̄ (rad), one per stencil (nv − 2; closed:
                                       nv); NULL = 0 (closed: the holonomy of the rest polygon's
                                       parallel transport spread evenly, a stress-free ring) */
    const cs_rod_edge_props *props; /* per-edge properties (nv − 1; closed: nv); copied */
} cs_rod_def;

/* Default definition (empty: nv = 0, all pointers NULL). */
cs_rod_def cs_rod_def_default(void);

/* Energy terms, for cs_rod_set_terms. */
enum { CS_ROD_STRETCH = 1, CS_ROD_BEND = 2, CS_ROD_TWIST = 4, CS_ROD_ALL = 7 };

/* Energy split by term. */
typedef struct cs_rod_energy_terms {
    double stretch, bend, twist;
} cs_rod_energy_terms;

typedef struct cs_rod cs_rod;

/* Build a rod; the rest polyline sets rest lengths, curvatures (material frames by
 * parallel transport plus rest twist) and the initial state (= rest state). */
cs_rod *cs_rod_create(const cs_rod_def *def, cs_error *err);
/* Free a rod and null the pointer. */
void cs_rod_destroy(cs_rod **rod);
/* Deep copy (state, frames, parameters). */
cs_rod *cs_rod_clone(const cs_rod *rod, cs_error *err);

/* Restrict energy, gradient, Hessian and mixed derivatives to some terms (CS_ROD_* bits). */
void cs_rod_set_terms(cs_rod *rod, unsigned terms);

/* Number of vertices. */
int64_t cs_rod_nvertices(const cs_rod *rod);
/* Number of edges (nv − 1; closed: nv). */
int64_t cs_rod_nedges(const cs_rod *rod);
/* True for a closed rod (a ring). */
bool cs_rod_closed(const cs_rod *rod);
/* Number of bending and twisting stencils (nv − 2; closed: nv). */
int64_t cs_rod_nstencils(const cs_rod *rod);
/* Number of variables 3 nv + ne. */
int64_t cs_rod_nvars(const cs_rod *rod);
/* Index of θ^j in x. */
int64_t cs_rod_theta_index(const cs_rod *rod, int64_t edge);
/* Write the rest configuration (rest polyline, θ = 0) into x. */
void cs_rod_rest_state(const cs_rod *rod, double *x);

/* Set a new deformed state: reference frames are transported edge by edge from the rest
 * material frames (space-parallel from rest to deformed, Bergou 2008); fails on zero-length edges. */
cs_status cs_rod_set_state(cs_rod *rod, const double *x, cs_error *err);
/* Time-parallel transport of the reference frames to the tangents of x (Bergou 2010) and
 * continuous update of the reference twist; call after every accepted step. */
cs_status cs_rod_update_frames(cs_rod *rod, const double *x, cs_error *err);

/* Elastic energy at x with the stored reference frames; terms may be NULL. */
double cs_rod_energy(const cs_rod *rod, const double *x, cs_rod_energy_terms *terms);
/* g += ∂E/∂x at x (exact when the frames were updated at x). */
void cs_rod_gradient_add(const cs_rod *rod, const double *x, double *g);
/* Matrix with the Hessian pattern, with offset: rod variable k maps to global offset+k. */
cs_sparse *cs_rod_hessian_pattern(const cs_rod *rod, cs_error *err);
/* (i, j) pairs of the Hessian pattern of one rod (upper triangle, local indices): count, then fill. */
int64_t cs_rod_hessian_pattern_pairs(const cs_rod *rod, int64_t *rows, int64_t *cols);
/* H += ∂²E/∂x² at x into a matrix whose pattern contains the rod's, rod variable k at global
 * index map[k] (map NULL = identity); map[k] < 0 drops that variable. */
void cs_rod_hessian_add(const cs_rod *rod, const double *x, const int64_t *map, cs_sparse *h);

/* Number of rest parameters (layout in the header note). */
int64_t cs_rod_nparams(const cs_rod *rod);
/* Copy the rest parameters into p. */
void cs_rod_params_get(const cs_rod *rod, double *p);
/* Replace the rest parameters (validated: positive lengths and scales, finite values). */
cs_status cs_rod_params_set(cs_rod *rod, const double *p, cs_error *err);
/* gp += ∂E/∂p at x with the stored frames (the energy's dependence on the rest parameters);
 * false on degenerate geometry (gp then partly updated). */
bool cs_rod_param_gradient_add(const cs_rod *rod, const double *x, double *gp);
/* out += (∂²E/∂p²) dp: the Hessian in all rest parameters at x with the stored frames (nparams
 * entries each); false on degenerate geometry. */
bool cs_rod_param_hvp(const cs_rod *rod, const double *x, const double *dp, double *out);
/* out += (∂²E/∂l̄²) dl: the Hessian in the rest lengths alone (ne entries each) at x; false on
 * degenerate geometry. */
bool cs_rod_rest_length_hvp(const cs_rod *rod, const double *x, const double *dl, double *out);
/* out_x += (∂²E/∂x∂p) dp: change of the gradient for a change of rest parameters. */
void cs_rod_mixed_jvp(const cs_rod *rod, const double *x, const double *dp, double *out_x);
/* out_p += wᵀ (∂²E/∂x∂p): the adjoint product. */
void cs_rod_mixed_vjp(const cs_rod *rod, const double *x, const double *w, double *out_p);

/* Lumped mass of every rod variable into m (cs_rod_nvars entries; kg for vertex coordinates, kg m²
 * for θ): each vertex carries half of each adjacent edge's mass ρA s² l̄ on each coordinate, each
 * θ its edge's inertia about the centreline ρ (I_uu + I_vv) s⁴ l̄ = ρA s² (B_uu + B_vv) s² / EA · l̄
 * (ρ I = ρA I / A, one modulus over the section). unit_density: ρA = 1 kg/m on every edge instead
 * (a metric of the geometry alone, independent of the material's density, for static analyses). */
void cs_rod_lumped_mass(const cs_rod *rod, bool unit_density, double *m);

/* Per-edge properties (section scale 1) of edge j (owned by the rod). Here and in the next two
 * accessors an index out of range is a caller bug (CS_ASSERT). */
const cs_rod_edge_props *cs_rod_edge(const cs_rod *rod, int64_t edge);
/* Material frame (d1, d2) and tangent t of edge j at x with the stored frames. */
void cs_rod_material_frame(const cs_rod *rod, const double *x, int64_t edge, double t[3],
                           double d1[3], double d2[3]);
/* Strains at interior vertex i (1..nv-2; closed: any vertex): material curvature κ_i (integrated),
 * twist m_i. */
void cs_rod_vertex_strain(const cs_rod *rod, const double *x, int64_t vertex, double kappa[2],
                          double *twist);
/* Views of the rest parameters (owned by the rod; layout in the header note): rest lengths
 * l̄ (ne entries), rest curvatures κ̄ (2 per stencil, stencil i at 2 (i − 1)), rest twists
 * m̄ (one per stencil, stencil i at i − 1), section scales s (ne entries); stencil i is at vertex i
 * (closed rods: stencil nv at vertex 0, cs_rod_def). */
const double *cs_rod_rest_lengths(const cs_rod *rod);
const double *cs_rod_rest_curvatures(const cs_rod *rod);
const double *cs_rod_rest_twists(const cs_rod *rod);
const double *cs_rod_section_scales(const cs_rod *rod);

/* ------------------------------------------------------------------------------------
 * A rod problem: one rod plus supports and loads, exposed as a cs_model for Newton.
 * Supports fix variables at their values in the state passed to the solver; loads add
 * the linear potential -f·x (point forces), -Σ m_v g·x_v (gravity, lumped masses
 * m_v = ½ Σ_adjacent ρA s² l̄) and the potential of point couples (cs_rod_problem_add_couple). */
typedef struct cs_rod_problem cs_rod_problem;

/* Wrap rod (borrowed, must outlive the problem) with no supports and no loads. */
cs_rod_problem *cs_rod_problem_create(cs_rod *rod, cs_error *err);
/* Free the problem and null the pointer (the rod is not freed). */
void cs_rod_problem_destroy(cs_rod_problem **p);
/* The rod of the problem (borrowed at creation). */
cs_rod *cs_rod_problem_rod(const cs_rod_problem *p);
/* Clamp an end (end = 0: vertices 0, 1 and θ^0; end = 1: the last two vertices and last θ);
 * CS_ERR_INVALID for a closed rod, which has no ends. */
cs_status cs_rod_problem_clamp(cs_rod_problem *p, int end, cs_error *err);
/* Fix the position of one vertex (pin); components with mask[c] false stay free (mask NULL = all). */
cs_status cs_rod_problem_pin(cs_rod_problem *p, int64_t vertex, const bool mask[3], cs_error *err);
/* Fix one edge's material angle θ^j. */
cs_status cs_rod_problem_fix_theta(cs_rod_problem *p, int64_t edge, cs_error *err);
/* Add a point force f (N) at a vertex. */
cs_status cs_rod_problem_add_force(cs_rod_problem *p, int64_t vertex, const double f[3],
                                   cs_error *err);
/* Add a point couple (moment) m (N m) at a vertex: it acts on the vertex's edges (half on each of
 * two), its part along an edge's rest tangent through the edge's material angle, the rest through
 * the turn of the edge about the couple's fixed axis (the potential in src/rod/rod_problem.c and
 * docs/equations.md "Point couples": exact for rotations about a fixed axis). */
cs_status cs_rod_problem_add_couple(cs_rod_problem *p, int64_t vertex, const double m[3], cs_error *err);
/* Set the gravity acceleration g (m/s²), e.g. (0, 0, -9.81); zero by default. */
cs_status cs_rod_problem_set_gravity(cs_rod_problem *p, const double g[3], cs_error *err);
/* Multiply every load (forces, gravity, couples) by factor, 1 by default: load steps that keep the
 * couples' angles continuous from one step to the next. */
cs_status cs_rod_problem_set_load_factor(cs_rod_problem *p, double factor, cs_error *err);
/* The model for cs_newton (callbacks use the problem; valid while it lives). */
cs_model cs_rod_problem_model(cs_rod_problem *p);
/* Fixed-variable mask (nvars entries, owned by the problem). */
const bool *cs_rod_problem_fixed(const cs_rod_problem *p);
/* Potential energy of the loads at x (negative work). */
double cs_rod_problem_load_energy(const cs_rod_problem *p, const double *x);
/* Reactions at x: forces the supports exert, r = ∂(E + loads)/∂x on fixed variables, 0 elsewhere (nvars entries):
 * forces (N) on fixed position components, torques (N m) about the tangent on fixed θ. */
void cs_rod_problem_reactions(const cs_rod_problem *p, const double *x, double *r);

#ifdef __cplusplus
}
#endif
#endif
