/* cshell — lowest eigenpairs of a sparse symmetric matrix, A x = λ x or A x = λ M x with a
 * positive diagonal M (a lumped mass), by shift-invert Lanczos (ARPACK dsaupd/dseupd, mode 3)
 * through the Cholesky backend of cshell/sparse.h.
 *
 * Design note. Shift-invert turns the lowest eigenvalues of A (soft modes, buckling modes, rigid
 * motions) into the largest ones of OP = (A − σM)⁻¹ M, which implicitly restarted Lanczos finds
 * with one factorization and a few dozen solves (Lehoucq, Sorensen & Yang, ARPACK Users' Guide,
 * SIAM 1998, §3.2 and §4.3). The backend factors L Lᵀ and reports (rather than factors) a
 * matrix that is not positive definite, so σ is chosen below the lowest eigenvalue: σ = −τ for
 * the first τ = τ0 growth^k that makes A + τM positive definite, τ0 relative to mean |diag A| /
 * mean M like the Newton solver's shift. Then every eigenvalue is above σ, the wanted ones are
 * the nearest to σ (largest |1/(λ − σ)|), and an indefinite A (a structure past buckling)
 * costs only the failed attempts, each stopped at its first negative pivot. This was preferred
 * to factoring A − σM with CHOLMOD's LDLᵀ for σ inside the spectrum: without pivoting, LDLᵀ of an
 * indefinite matrix is not backward stable, and an L Lᵀ that succeeds proves where σ lies.
 *
 * The symbolic analysis of the first matrix is kept and reused while later matrices have the
 * same pattern (Newton's reduced Hessians); another pattern is analyzed anew. ARPACK keeps
 * internal state between reverse-communication calls: one solve at a time in a process. */
#ifndef CSHELL_EIGEN_H
#define CSHELL_EIGEN_H

#include "cshell/base.h"
#include "cshell/sparse.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Options of the eigen-solver. */
typedef struct cs_eigen_def {
    int ncv;              /* Lanczos basis size, in (nev, n]; 0 = min(n, max(2 nev + 1, nev + 16)); default 0 */
    double tol;           /* relative accuracy of the Ritz values of OP (ARPACK's tol; 0 = machine
                             precision); default 1e-12 */
    int max_restarts;     /* implicit restarts before CS_NOT_CONVERGED; default 500 */
    double shift_initial; /* first τ relative to mean |diag A| / mean M; default 1e-8 */
    double shift_growth;  /* τ ← growth τ until A + τM factors; default 4 */
    int max_shifts;       /* shift increases before giving up (CS_ERR_NUMERIC); default 80 */
    /* Optional: asked before every application of the operator in the Lanczos iteration; true stops
     * the solve (CS_NOT_CONVERGED, report.cancelled, values NaN), e.g. an interactive tool's cancel
     * button; default NULL. */
    bool (*cancel)(void *ctx);
    void *cancel_ctx;     /* passed to cancel; default NULL */
} cs_eigen_def;

/* Default options (documented per field above). */
cs_eigen_def cs_eigen_def_default(void);

/* What a solve did. */
typedef struct cs_eigen_report {
    int nconv;             /* converged eigenpairs */
    int restarts;          /* implicit restarts taken */
    int64_t solves;        /* applications of (A − σM)⁻¹ */
    int factorizations;    /* numeric factorizations (the failed shifts included) */
    double shift;          /* σ (below every eigenvalue) */
    double seconds;        /* wall time */
    bool cancelled;        /* stopped by cs_eigen_def.cancel */
} cs_eigen_report;

/* A reusable eigen-solver: its factorization (analysis kept per pattern) and options. */
typedef struct cs_eigen cs_eigen;

/* Create a solver (def NULL = defaults); NULL with err set on bad options or no memory. */
cs_eigen *cs_eigen_create(const cs_eigen_def *def, cs_error *err);
/* Free the solver and null the pointer. */
void cs_eigen_destroy(cs_eigen **e);
/* The nev lowest eigenpairs of A x = λ M x (M = diag(mass), mass NULL = identity), 1 <= nev < n:
 * values ascending (nev entries); vectors (optional, n × nev, column k at k n) M-orthonormal.
 * CS_NOT_CONVERGED when fewer than nev pairs converged (values then NaN); CS_ERR_INVALID for bad
 * arguments, non-finite entries or a mass that is not positive. */
cs_status cs_eigen_lowest(cs_eigen *e, const cs_sparse *a, const double *mass, int nev, double *values,
                          double *vectors, cs_eigen_report *report, cs_error *err);

#ifdef __cplusplus
}
#endif
#endif
