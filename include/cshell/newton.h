/* cshell — sparse Newton minimizer on a small model interface.
 *
 * Design note: the solver knows nothing about rods. A model gives its number of
 * variables, energy, gradient and Hessian (into a pattern fixed at creation).
 * Fixed variables are eliminated: their values stay as given in x and their rows
 * and columns are removed from the factored system. Each iteration factors the
 * reduced Hessian with CHOLMOD (symbolic analysis reused); an indefinite Hessian
 * is shifted by tau*M (M = model's diagonal scale, identity by default), tau grown
 * until the factorization succeeds; the step is accepted by Armijo backtracking
 * on the energy, and after a shifted factorization also lengthened (doubled while the energy
 * keeps falling: the shift, not the energy, set its length); a much lengthened step also lets
 * the next shift search start lower. Convergence is on the norm of the free gradient, relative to the
 * first iterate's (plus an absolute floor), or on the Newton decrement when the
 * predicted energy decrease falls below the energy's own precision. The final state is called stable when
 * the unmodified reduced Hessian factors (positive definite). */
#ifndef CSHELL_NEWTON_H
#define CSHELL_NEWTON_H

#include "cshell/base.h"
#include "cshell/sparse.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A minimization problem. Callbacks return CS_OK or an error status (filled into err). */
typedef struct cs_model {
    void *ctx;     /* passed to every callback */
    int64_t nvars; /* number of variables */
    /* Energy at x. May be called at trial points of the line search. */
    cs_status (*energy)(void *ctx, const double *x, double *energy, cs_error *err);
    /* Gradient at x; only called at points passed to accept() (or the initial point). */
    cs_status (*gradient)(void *ctx, const double *x, double *grad, cs_error *err);
    /* Hessian at x into h (pattern from hessian_pattern, values zeroed by the solver). */
    cs_status (*hessian)(void *ctx, const double *x, cs_sparse *h, cs_error *err);
    /* Optional: gradient and Hessian at x in one call (h zeroed by the solver), for models whose
     * Hessian assembly computes the gradient anyway. Used at the initial and every accepted
     * point, where the Hessian is always needed next (the next step, or the final stability
     * check). NULL: gradient and hessian are called separately. */
    cs_status (*gradient_hessian)(void *ctx, const double *x, double *grad, cs_sparse *h, cs_error *err);
    /* New matrix holding the Hessian's pattern (the solver owns and destroys it). */
    cs_sparse *(*hessian_pattern)(void *ctx, cs_error *err);
    /* Called once at the start and after every accepted step (e.g. to update reference
     * frames); x may be modified in place (e.g. re-basing of rotation variables). May be NULL. */
    cs_status (*accept)(void *ctx, double *x, cs_error *err);
    /* Optional: correct the line search's trial point xt = x + alpha d in place (x: the current
     * accepted point), by a second-order amount (a retraction, e.g. restoring lengths that a
     * straight step stretches); fixed entries must stay. May be NULL. */
    cs_status (*retract)(void *ctx, const double *x, double *xt, cs_error *err);
    /* Optional diagonal scale (nvars entries) for the Hessian shift; NULL = identity. */
    const double *shift_scale;
} cs_model;

/* Newton options. */
typedef struct cs_newton_def {
    int max_iter;         /* iteration limit; default 100 */
    double gtol_rel;      /* stop when |g_free| <= gtol_rel*|g_free(x0)| ...; default 1e-10 */
    double gtol_abs;      /* ... or |g_free| <= gtol_abs; default 1e-12 */
    double energy_tol;    /* ... or the Newton step predicts an energy decrease -g·d below
                             energy_tol*|E| (round-off floor of stiff problems); default 1e-14 */
    double step_tol;      /* ... or the unshifted Newton step is below round-off:
                             max|d| <= step_tol*max(1, max|x_free|); default 1e-13 */
    bool negative_curvature; /* on an indefinite Hessian, add a direction of negative curvature
                                (escapes saddles such as a straight column past its Euler load
                                or a flat linkage that must buckle); default true */
    const double *escape_hint; /* optional nvars vector (borrowed): at a symmetric saddle (g ⟂ the
                                  negative-curvature direction) the step goes along +hint's side;
                                  default NULL (sign from the gradient alone) */
    bool stop_on_indefinite; /* return CS_NOT_POSDEF (report.indefinite_stop) at the first iterate whose
                                reduced Hessian does not factor, before any shifted step: x is that
                                iterate, accepted, with its Hessian in cs_newton_hessian, so that the
                                caller can analyse the instability (e.g. branch switching along the
                                critical eigenvector) instead of the solver picking a side; default false */
    double armijo_c1;     /* sufficient decrease constant; default 1e-4 */
    int max_backtracks;   /* line search halvings before declaring a stall; default 40 */
    int max_expansions;   /* doublings of the step beyond alpha = 1 after a shifted (indefinite)
                             Hessian, while the energy keeps falling; default 10 (0 = none) */
    int max_dampings;     /* after a shifted step whose full length fails the Armijo test: times the
                             shift is raised by damping_growth and the step solved again before
                             the line search backtracks; default 0 (backtrack at once; deployment's
                             correctors use 8, cs_deploy_def_default) */
    double damping_growth; /* factor of those raises, in (1, 1000]; default 2 */
    double shift_initial; /* first shift tau when the Hessian is indefinite (relative to mean |diag|); default 1e-8 */
    double shift_growth;  /* tau <- growth*tau until the factorization succeeds; default 4 */
    double shift_floor_min; /* after a shifted step that had to be lengthened growth² times or more,
                               the next shift search starts growth times lower, down to this
                               fraction of shift_initial (a step that backtracks raises it back);
                               default 1e-2, 1 = always start at shift_initial */
    int max_shifts;       /* shift increases before giving up (CS_NOT_POSDEF); default 60 */
    bool verbose;         /* print one line per iteration to stderr; default false */
    /* Optional: called after every accepted iteration with its number, the energy and the free
     * gradient's norm (e.g. a progress line on a terminal); default NULL. */
    void (*iteration)(void *ctx, int iteration, double energy, double grad_norm);
    void *iteration_ctx;  /* passed to iteration; default NULL */
    /* Optional: asked before every iteration; true stops the solve there (CS_NOT_CONVERGED,
     * report.cancelled, x the last accepted iterate), e.g. an interactive tool's cancel button;
     * default NULL. */
    bool (*cancel)(void *ctx);
    void *cancel_ctx;     /* passed to cancel; default NULL */
} cs_newton_def;

/* Default options (documented per field above). */
cs_newton_def cs_newton_def_default(void);

/* What a solve did. */
typedef struct cs_newton_report {
    cs_status status;        /* CS_OK (converged), CS_NOT_CONVERGED, CS_STALLED, CS_NOT_POSDEF */
    int iterations;          /* Newton iterations performed */
    double energy;           /* final energy */
    double grad_norm;        /* final norm of the free gradient */
    double grad_norm0;       /* initial norm of the free gradient */
    bool stable;             /* unmodified reduced Hessian positive definite at the final point */
    int shifted_iterations;  /* iterations that needed a Hessian shift */
    bool indefinite_stop;    /* stopped at an indefinite Hessian (cs_newton_def.stop_on_indefinite) */
    bool cancelled;          /* stopped by cs_newton_def.cancel */
    double seconds_total;    /* wall time of the solve */
    double seconds_factor;   /* time in numeric factorizations */
    double seconds_assembly; /* time in gradient + Hessian callbacks */
    double seconds_energy;   /* time in energy callbacks (line search) */
    int64_t factorizations;  /* numeric factorizations */
} cs_newton_report;

/* A reusable solver: pattern, reduced system, factorization, workspace. */
typedef struct cs_newton cs_newton;

/* Create a solver for model with fixed[i] true for eliminated variables (NULL = none fixed). */
cs_newton *cs_newton_create(const cs_model *model, const bool *fixed, const cs_newton_def *def,
                            cs_error *err);
/* Free the solver and null the pointer. */
void cs_newton_destroy(cs_newton **s);
/* Change the stopping rules of later solves (max_iter, gtol_rel, gtol_abs as in cs_newton_def)
 * without repeating the symbolic analysis. */
cs_status cs_newton_set_stopping(cs_newton *s, int max_iter, double gtol_rel, double gtol_abs, cs_error *err);
/* Replace every option of later solves (validated as at creation; the pattern, the symbolic
 * analysis and the last factorization stay). */
cs_status cs_newton_set_def(cs_newton *s, const cs_newton_def *def, cs_error *err);
/* The options of later solves. */
cs_newton_def cs_newton_get_def(const cs_newton *s);
/* Minimize from x (in/out, nvars entries); fixed entries keep their values. */
cs_status cs_newton_solve(cs_newton *s, double *x, cs_newton_report *report, cs_error *err);
/* cs_newton_solve without iterations: accept x, evaluate energy and gradient, assemble and factor the
 * Hessian there (report->stable; the factorization is the one cs_newton_solve_last uses). For a
 * point that is already an equilibrium (a restored state): its derivatives, bitwise as they were. */
cs_status cs_newton_factor_at(cs_newton *s, double *x, cs_newton_report *report, cs_error *err);
/* Solve H_ff y_f = b_f with the last unshifted factorization of the reduced Hessian at the
 * final point (fixed entries of y are set to 0); for sensitivities and adjoints. */
cs_status cs_newton_solve_last(cs_newton *s, const double *b, double *y, cs_error *err);
/* The full Hessian assembled at the last point (owned by the solver). */
const cs_sparse *cs_newton_hessian(const cs_newton *s);
/* The last gradient (nvars entries, owned by the solver): reaction forces are -g on fixed vars. */
const double *cs_newton_gradient(const cs_newton *s);

#ifdef __cplusplus
}
#endif
#endif
