/* Test fixture shared by the deployment and modes tests: na x nb nets of straight segments,
 * family A rod i through joints (i, 0..nb-1), family B rod j through joints (0..na-1, j), rods
 * ending at joints. */
#ifndef CS_TEST_LINKAGE_NET_H
#define CS_TEST_LINKAGE_NET_H

#include "cshell/linkage.h"

/* How to build a net. */
typedef struct cs_test_net {
    int na, nb;
    bool polar;    /* joint (i, j) at r_i (cos θ_j, sin θ_j) (incompatible); else a rhombic lattice */
    double s;      /* lattice spacing, or radial spacing (m) */
    double beta;   /* rhombic: angle of the B direction; polar: angular spacing dθ (rad) */
    double r0;     /* polar: inner radius (m) */
    cs_rod_edge_props props;
    bool average;  /* average-angle mode */
    int64_t pin;   /* pinned joint (rigid motion), -1 = none */
} cs_test_net;

/* Index of joint (i, j). */
int64_t cs_test_net_joint(const cs_test_net *g, int i, int j);
/* The net's linkage (6 edges per segment); fails the test when it cannot be built. */
cs_linkage *cs_test_net_linkage(const cs_test_net *g);
/* A 3 x 3 rhombic grid: a pantograph (compatible), average-angle mode, joint 0 pinned. */
cs_test_net cs_test_rhombic_net(void);
/* A 3 x 3 polar net: family A polygonal arcs r = const (kinked at the middle joints), family B
 * radial. Rigid in the plane (not a pantograph), so deploying strains it; in-plane bending is
 * stiff (B_uu) and out-of-plane bending soft (B_vv), so it buckles out of plane. Average-angle
 * mode, joint 0 pinned. */
cs_test_net cs_test_polar_net(void);
/* A cross of two straight rods through one joint at the origin: rod A along x, rod B along y,
 * each arm of length L (segments 0, 1: rod A's arms toward −x, +x; 2, 3: rod B's), N edges per
 * segment. With the joint clamped (p, ω, α fixed) the arm of rod A toward +x is a cantilever of
 * length L clamped at the joint. Isotropic bending stiffness EI. */
cs_linkage *cs_test_cross(double L, double EI, double EA, double rhoA, int64_t N);
/* The fixed mask that clamps the cross's joint (position, rotation, opening angle; cs_free it). */
bool *cs_test_clamp_joint(const cs_linkage *lk);
/* The net's state moved off its rest state (joint positions and rotations, the segments' own
 * variables; seeded) and accepted there, so that joint-edge tangents, hence the joint maps' second
 * derivatives, are generic; a copy of it (cs_free it). */
double *cs_test_net_perturbed(cs_linkage *lk, uint64_t seed);
/* cs_linkage_create(def) must fail with CS_ERR_INVALID and a message containing fragment (printed). */
void cs_test_expect_linkage_error(const cs_linkage_def *def, const char *fragment);
/* A copy of the linkage's accepted state (cs_free it). */
double *cs_test_state_copy(const cs_linkage *lk);

#endif
