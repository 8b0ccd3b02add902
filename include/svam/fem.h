/* svam/fem.h — P1 finite elements for the Laplace equation on a tetrahedral mesh:
 * stiffness matrix in CSR, Dirichlet elimination, preconditioned conjugate gradients
 * (Jacobi, IC(0), smoothed-aggregation algebraic multigrid) and per-tet gradients.
 *
 * The module knows nothing of Voronoi cells or TetGen: it works on any svam_tetmesh
 * (V #nv×3 doubles, T #nt×4 uint32, every tet positively oriented; see common.h).
 *
 * Sign convention: K is the matrix of the bilinear form a(u, v) = ∫ ∇u·∇v, i.e. the
 * NEGATIVE Laplacian: K is symmetric positive semi-definite, its diagonal is positive,
 * every row sums to zero (constants are in its null space). After eliminating at least
 * one Dirichlet vertex per connected piece of the mesh the remaining system is SPD.
 *
 * Threads: the solver uses up to `threads` POSIX threads internally (created and joined
 * inside each call; no global state). Results are deterministic: reductions run over
 * fixed blocks in a fixed order, so the same input gives byte-identical output whatever
 * the timing and whatever the number of threads.
 *
 * Memory: every array comes from ctx's allocator (large ones get the huge-page advice
 * described at svam_allocator in common.h).
 *
 * Progress and cancellation: svam_fem_solve_laplace and svam_fem_pcg report through
 * ctx->progress with stage "fem" (solve_laplace: 0 at the start, 0.1 after assembly; both:
 * 0.2 after the preconditioner setup, then 0.2 + 0.8·log(residual)/log(rel_tol) every 4
 * iterations); a nonzero return cancels (SVAM_E_CANCELLED, everything freed, u untouched).
 */
#ifndef SVAM_FEM_H
#define SVAM_FEM_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Compressed sparse row matrix, n×n (square).
 *   rowptr: n+1 size_t (size_t, not uint32, so that nnz may exceed 2^32);
 *           row i occupies entries rowptr[i] .. rowptr[i+1]-1, rowptr[0] = 0, rowptr[n] = nnz.
 *   col:    nnz uint32 column indices, strictly increasing within each row for matrices
 *           made by svam_fem_assemble_laplace (the diagonal is always stored);
 *   val:    nnz doubles.
 * Arrays returned by svam functions are allocated with ctx's allocator and owned by the
 * caller; release with svam_csr_free. Matrices passed IN are only read. */
typedef struct svam_csr {
    size_t n;
    size_t nnz;
    size_t *rowptr;
    uint32_t *col;
    double *val;
} svam_csr;

/* Free the arrays through ctx's allocator and zero the struct. NULL-safe. */
void svam_csr_free(svam_ctx *ctx, svam_csr *A);

/* y = A x. x, y: #A->n doubles (must not overlap). Single-threaded helper for callers. */
void svam_csr_mul(const svam_csr *A, const double *x, double *y);

/* P1 stiffness matrix K (#nv×#nv) of mesh m: K_ij = Σ_tets ∫ ∇φ_i·∇φ_j.
 * Pattern: the diagonal plus both directions of every unique mesh edge, columns sorted.
 * Exactly symmetric (K_ij and K_ji are the same double, bit for bit); the diagonal of a
 * row is minus the sum of the element off-diagonals, so K·1 = 0 up to round-off.
 * A vertex used by no tet gets an empty row except a 0 diagonal. Runs on 2 threads
 * (rows are assembled independently: the result does not depend on it).
 * Errors: SVAM_E_INVALID_ARG (NULL arguments, more than 2^32-1 vertices),
 *         SVAM_E_BAD_MESH (vertex index out of range, a tet that is not positively oriented
 *         or has non-finite coordinates: the message names the first such tet),
 *         SVAM_E_NOMEM. On failure *K is zeroed. */
svam_status svam_fem_assemble_laplace(svam_ctx *ctx, const svam_tetmesh *m, svam_csr *K);

typedef enum svam_precond {
    SVAM_PRECOND_JACOBI = 0, /* diagonal scaling; uses all threads */
    SVAM_PRECOND_IC0 = 1,    /* incomplete Cholesky, zero fill (serial triangular solves);
                                on a non-positive pivot it retries with a diagonal shift
                                (A + s·diag(A), s = 1e-3, 1e-2, 1e-1) and then falls back
                                to Jacobi; the report says which was used */
    SVAM_PRECOND_AMG = 2     /* smoothed-aggregation algebraic multigrid V-cycle with
                                symmetric block-hybrid Gauss–Seidel smoothing (a symmetric
                                positive definite preconditioner); falls back to Jacobi if
                                the hierarchy cannot be built. The default. */
} svam_precond;

typedef struct svam_solver_options {
    size_t struct_size;    /* = sizeof(svam_solver_options); set by svam_solver_options_init */
    svam_precond precond;  /* default SVAM_PRECOND_AMG */
    double rel_tol;        /* stop when ||b - A x||_2 <= rel_tol ||b||_2; default 1e-8, in (0, 1) */
    int max_iter;          /* iteration cap, default 1000 (must be >= 1) */
    int threads;           /* worker threads including the caller; 0 = auto (2), max 64 */
    int use_initial_guess; /* svam_fem_solve_laplace: nonzero = start from the free values
                              of u as given (must be finite); 0 (default) = start from 0 */
} svam_solver_options;

/* Defaults as listed above. */
void svam_solver_options_init(svam_solver_options *opt);

typedef struct svam_solver_report {
    size_t struct_size;      /* caller sets = sizeof(svam_solver_report) (or call _init) */
    int iterations;          /* PCG iterations done */
    double rel_residual;     /* final ||b - A x|| / ||b|| (recurrence residual; 0 when b = 0) */
    double assemble_seconds; /* wall time of assembly (solve_laplace only) */
    double setup_seconds;    /* preconditioner setup */
    double solve_seconds;    /* PCG iterations */
    size_t unknowns;         /* free unknowns (system size) */
    size_t nnz;              /* nonzeros of the reduced system */
    svam_precond precond_used; /* may differ from the request: IC0 -> JACOBI on breakdown,
                                  AMG -> JACOBI if the hierarchy failed */
    int ic0_shifted;         /* 1 if IC(0) needed a diagonal shift */
    int amg_levels;          /* levels of the AMG hierarchy (0 when not AMG) */
    double amg_operator_complexity; /* Σ nnz(levels) / nnz(fine) */
} svam_solver_report;

/* Zero a report and set struct_size. */
void svam_solver_report_init(svam_solver_report *rep);

/* Solve A x = b by preconditioned CG. A: SPD n×n CSR with the diagonal stored (only
 * read). IC0 and AMG need strictly increasing columns in every row: with unsorted rows they
 * fall back to Jacobi (reported in precond_used, logged through ctx->log). b: #n doubles; x: #n doubles, in: initial guess, out: solution.
 * opt may be NULL (defaults); rep may be NULL.
 * Errors: SVAM_E_INVALID_ARG (bad options, a non-positive or non-finite diagonal,
 *         non-finite b or x), SVAM_E_NOT_CONVERGED (cap reached: x holds the last iterate and
 *         the message gives the residual), SVAM_E_CANCELLED (x unspecified), SVAM_E_NOMEM. */
svam_status svam_fem_pcg(svam_ctx *ctx, const svam_csr *A, const double *b, double *x,
                         const svam_solver_options *opt, svam_solver_report *rep);

/* Solve -∇²u = 0 (P1) with Dirichlet values: vertex i is fixed where is_dirichlet[i] != 0.
 *   is_dirichlet: #nv uint8; u: #nv doubles, in: the Dirichlet values (free entries are
 *   ignored unless opt->use_initial_guess), out: the solution (Dirichlet entries unchanged).
 * The Dirichlet unknowns are eliminated (known values moved to the right-hand side) so the
 * system is SPD; internally the free unknowns are numbered along a Morton curve of their
 * coordinates (cache locality whatever the mesher's vertex order), u is returned in the
 * caller's numbering; the solution depends only on the geometry, not on the vertex order.
 * A free vertex used by no tet is not an unknown: it gets u = 0. A connected piece of the
 * mesh without any Dirichlet vertex is singular but consistent (zero right-hand side): it
 * gets u = 0 with every preconditioner (AMG logs a warning through ctx->log).
 * opt may be NULL (defaults), rep may be NULL.
 * Errors: those of svam_fem_assemble_laplace and svam_fem_pcg; on any failure u is left
 * as it was given. */
svam_status svam_fem_solve_laplace(svam_ctx *ctx, const svam_tetmesh *m,
                                   const uint8_t *is_dirichlet, double *u,
                                   const svam_solver_options *opt, svam_solver_report *rep);

/* Gradient of the P1 field u in each tet: grad #nt×3 doubles (caller-allocated),
 * u #nv doubles. Errors: SVAM_E_INVALID_ARG, SVAM_E_BAD_MESH (as for assembly). */
svam_status svam_fem_gradient(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                              double *grad);

/* Estimated interpolation error of the P1 field in each tet: err[t] ≈ the largest
 * |u − I_h u| inside tet t, where u is the exact field and I_h u its linear interpolant,
 * estimated as h_t² ‖H_t‖₂ / 8 with h_t the tet's longest edge and H_t a recovered
 * Hessian: the gradient, in the tet, of the linear interpolant of a recovered nodal
 * gradient (at each vertex, the volume-weighted mean of the element gradients of the
 * tets around it that belong to the same piece as t), symmetrised. A level set of u_h
 * then lies about err[t] / |∇u_h| from the exact one (the error of the nodal values
 * themselves is not included: it shrinks with the mesh like the interpolation error).
 * It errs on the safe side: on the spherical capacitor (tests/fem/test_estimate.c) the
 * estimated level-set displacement is 3 to 4 times the measured one.
 * Exact for fields whose recovered gradient is exact: 0 for a linear u; for a quadratic
 * u, H_t is its Hessian in every tet whose vertices' patches see only tets of a
 * translation-invariant lattice.
 *   u:     #nv doubles, the field;
 *   piece: #nt int32 or NULL: tets of different pieces are never averaged together
 *          (the gradient of the field jumps across the walls between pieces, e.g. the
 *          Voronoi cells of the SVAM); NULL = one piece;
 *   err:   #nt doubles, caller-allocated, out (units of u).
 * Errors: SVAM_E_INVALID_ARG, SVAM_E_BAD_MESH (as for assembly), SVAM_E_NOMEM. */
svam_status svam_fem_interpolation_error(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                         const int32_t *piece, double *err);

#ifdef __cplusplus
}
#endif
#endif
