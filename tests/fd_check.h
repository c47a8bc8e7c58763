/* Finite-difference checks of any cs_model (cshell/newton.h): its gradient against central
 * differences of its energy, its Hessian against the symmetrized Jacobian of its gradient and
 * against second differences of its energy, with relative errors and explicit tolerances.
 *
 * Models whose derivatives are exact only at accepted points (the rod and the linkage: frames
 * and joint rotations are re-based by accept, include/cshell/linkage.h) are handled as Newton
 * uses them: x is accepted first (accept may change it, e.g. fold the joint rotations ω to 0);
 * the energy differences keep that chart (the energy is exact anywhere); every gradient of the
 * Jacobian check is taken at an accepted perturbed point, between a save and a restore of the
 * model's chart. The chart change adds terms to the Jacobian that are antisymmetric (first
 * order in the step), which the symmetrization removes.
 *
 * Directions: every coordinate direction (optionally only those of a mask), or a number of
 * random unit directions v_k (non-zero on the mask only). With directions V, the checks compare
 *   g·v_k                     with (E(x + h v_k) − E(x − h v_k)) / 2h,
 *   v_iᵀ H v_j                with ½ (v_iᵀ D_j + v_jᵀ D_i), D_j = (g(x + h v_j) − g(x − h v_j)) / 2h,
 *   v_iᵀ H v_j                with energy second differences (E(++) − E(+−) − E(−+) + E(−−)) / 4h²,
 * each as |a − b| / max(|b|, floor) over the whole vector or matrix (Euclidean / Frobenius). In
 * coordinate mode the energy second differences of entries outside the Hessian pattern are also
 * measured (they must vanish). */
#ifndef CS_TEST_FD_CHECK_H
#define CS_TEST_FD_CHECK_H

#include <stdbool.h>
#include <stdint.h>

#include "cshell/linkage.h"
#include "cshell/newton.h"
#include "cshell/rod.h"

/* What to check and how. */
typedef struct cs_test_fd_def {
    const bool *mask;      /* optional nvars entries: only these directions; NULL = all */
    int ndirections;       /* 0: coordinate directions; > 0: that many random directions */
    uint64_t seed;         /* of the random directions */
    double h_gradient;     /* step of the energy differences for the gradient; default 1e-6 */
    double h_jacobian;     /* step of the gradient differences; default 1e-6 */
    double h_energy2;      /* step of the energy second differences; default 1e-4 */
    double floor;          /* floor of the relative errors' denominators; default 1e-8 */
    double tol_gradient;   /* gradient tolerance; default 1e-8 */
    double tol_jacobian;   /* Hessian vs gradient Jacobian; default 1e-8; 0 = not checked */
    double tol_energy2;    /* Hessian vs energy second differences; default 1e-6; 0 = not checked */
    double tol_outside;    /* energy second differences outside the pattern, relative to the
                              largest entry (coordinate mode with tol_energy2); default 1e-6 */
    /* Chart of a model with accept (required then for the Jacobian check): save before
     * accepting a perturbed point, restore after its gradient. */
    void *chart_ctx;
    void (*save)(void *chart_ctx);
    void (*restore)(void *chart_ctx);
} cs_test_fd_def;

/* Measured relative errors (negative: not checked) and the verdict. */
typedef struct cs_test_fd_report {
    int64_t ndirections;   /* directions checked */
    double gradient;       /* g·v against central differences of E */
    double jacobian;       /* Vᵀ H V against the symmetrized Vᵀ D */
    double energy2;        /* Vᵀ H V against energy second differences */
    double outside;        /* max |second difference| outside the pattern / max |entry| */
    bool pass;             /* every checked error within its tolerance */
} cs_test_fd_report;

/* Defaults (documented per field above). */
cs_test_fd_def cs_test_fd_def_default(void);
/* Accept x (in/out: accept may re-base it), then run the checks of def at x; fails the test on
 * a callback error. The model is left accepted at x. */
cs_test_fd_report cs_test_fd_check(const cs_model *m, double *x, const cs_test_fd_def *def);
/* Print each measured error with its tolerance (label prefixed) and fail the test if above. */
void cs_test_fd_expect(const char *label, const cs_test_fd_report *r, const cs_test_fd_def *def);

/* The check of def on a rod alone (its rod problem's model without supports or loads; the chart:
 * its reference frames and twists), at x. */
cs_test_fd_report cs_test_fd_check_rod(cs_rod *rod, double *x, const cs_test_fd_def *def);
/* The check of def on a rod problem's model (energy with its loads; its supports are ignored, the
 * directions are def's), the chart as for cs_test_fd_check_rod. */
cs_test_fd_report cs_test_fd_check_rod_problem(cs_rod_problem *p, double *x, const cs_test_fd_def *def);
/* The check of def on a linkage's model (the chart: its snapshot of frames and state), at q. */
cs_test_fd_report cs_test_fd_check_linkage(cs_linkage *lk, double *q, const cs_test_fd_def *def);
/* That check in coordinate directions, then in 8 random ones (seeded), each expected (label first). */
void cs_test_fd_expect_linkage(cs_linkage *lk, double *q, cs_test_fd_def *def, uint64_t seed, const char *label);

#endif
