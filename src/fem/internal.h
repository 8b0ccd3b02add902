/* fem/internal.h — private helpers of the fem module: a small fork-join thread team,
 * block-partitioned kernels with deterministic reductions, CSR building blocks,
 * the preconditioner interface and the AMG hierarchy. Not installed. */
#ifndef SVAM_FEM_INTERNAL_H
#define SVAM_FEM_INTERNAL_H

#include "svam/fem.h"
#include "core/internal.h"

/* ---- thread team (pool.c) ---------------------------------------------------------
 * A team of nthreads (the caller is thread 0). svam__team_run runs fn(arg, tid) on every
 * member and returns when all are done. Work is split by the callee using
 * svam__team_range over fixed blocks, so results never depend on timing. */
typedef struct svam__team svam__team;
typedef void (*svam__team_fn)(void *arg, int tid);

/* Create a team; if threads cannot be started the team simply has fewer members. */
svam_status svam__team_create(svam_ctx *ctx, int nthreads, svam__team **out);
void svam__team_destroy(svam_ctx *ctx, svam__team *team);
int svam__team_size(const svam__team *team);
void svam__team_run(svam__team *team, svam__team_fn fn, void *arg);

/* Rows per reduction block: partial sums are taken per block and added in block order,
 * which makes every dot product independent of the number of threads. */
#define SVAM__BLOCK 4096

/* Blocks [*b0, *b1) of nblocks for member tid of nthreads (contiguous, balanced). */
void svam__team_range(size_t nblocks, int tid, int nthreads, size_t *b0, size_t *b1);

size_t svam__nblocks(size_t n);

/* Σ_{k in [k0,k1)} val[k] x[col[k]] with four partial sums: a single running sum is
 * bound by the floating-point add latency. The order is fixed, so it is deterministic. */
static inline double svam__sparse_dot(const double *restrict val,
                                      const uint32_t *restrict col,
                                      const double *restrict x, size_t k0, size_t k1)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    size_t k = k0;
    for (; k + 4 <= k1; k += 4) {
        s0 += val[k] * x[col[k]];
        s1 += val[k + 1] * x[col[k + 1]];
        s2 += val[k + 2] * x[col[k + 2]];
        s3 += val[k + 3] * x[col[k + 3]];
    }
    for (; k < k1; k++)
        s0 += val[k] * x[col[k]];
    return (s0 + s1) + (s2 + s3);
}

/* ---- vector / matrix kernels (kernels.c), all parallel over the team ---------------- */
typedef struct svam__kern {
    svam__team *team;
    double *partial; /* scratch: >= 2 * svam__nblocks(max n) doubles */
} svam__kern;

/* y = A x and return p·y (p may be x). */
double svam__spmv_dot(svam__kern *k, const svam_csr *A, const double *x, double *y,
                      const double *p);
double svam__dot(svam__kern *k, size_t n, const double *a, const double *b);
/* x += alpha p; r -= alpha q; returns r·r. */
double svam__cg_update(svam__kern *k, size_t n, double alpha, const double *p, double *x,
                       const double *q, double *r);
/* p = z + beta p. */
void svam__cg_direction(svam__kern *k, size_t n, double beta, const double *z, double *p);
/* r = b - A x. */
void svam__residual(svam__kern *k, const svam_csr *A, const double *b, const double *x,
                    double *r);
/* z = dinv .* r, returns r·z. */
double svam__jacobi_dot(svam__kern *k, size_t n, const double *dinv, const double *r,
                        double *z);

/* ---- CSR helpers (csr.c) ----------------------------------------------------------- */
svam_status svam__csr_alloc(svam_ctx *ctx, size_t n, size_t nnz, svam_csr *A);
/* Transpose of an m-row matrix with ncols columns: At is ncols×m (stored with
 * At->n = ncols; rows of At list source rows in increasing order). Row-parallel; the result
 * does not depend on the team. */
svam_status svam__csr_transpose(svam_ctx *ctx, svam__team *team, const svam_csr *A, size_t m,
                                size_t ncols, svam_csr *At);
/* C = A B, A has m rows, B has ncols columns (C->n = m). Row-parallel, two passes. */
svam_status svam__csr_matmul(svam_ctx *ctx, svam__team *team, const svam_csr *A, size_t m,
                             const svam_csr *B, size_t ncols, svam_csr *C);
/* Drop the exact zeros off the diagonal, in place (rowptr, col, val and nnz updated; the
 * arrays keep their allocated size). Parallel over fixed row blocks. */
svam_status svam__csr_drop_zeros(svam_ctx *ctx, svam__team *team, svam_csr *A);
/* Inverse diagonal (#n doubles, allocated). Fails (INVALID_ARG) on a missing,
 * non-positive or non-finite diagonal entry, naming the row. */
svam_status svam__inv_diag(svam_ctx *ctx, const svam_csr *A, double **dinv);

/* ---- assembly (assemble.c) ---------------------------------------------------------
 * Assemble the stiffness rows of the vertices with map[v] != SVAM__NONE, renumbered by
 * map (columns too); entries in columns with map[j] == NONE are multiplied by u[j] and
 * subtracted from rhs[map[i]] (rhs: #rows doubles, zeroed by the caller). map == NULL:
 * the full matrix, rhs unused. */
#define SVAM__NONE 0xFFFFFFFFu
svam_status svam__assemble(svam_ctx *ctx, svam__team *team, const svam_tetmesh *m,
                           const uint32_t *map, size_t nrows, const double *u, double *rhs,
                           svam_csr *K);
svam_status svam__check_mesh(svam_ctx *ctx, const svam_tetmesh *m);
/* Element geometry of tet t (#4 vertex ids into V): c[l] = D ∇λ_l for the barycentric
 * coordinates λ_l, with D = 6·volume returned (> 0 for a positively oriented tet).
 * Computed from the tet's own vertex order only (assemble.c). */
double svam__tet_grads(const double *V, const uint32_t *t, double c[4][3]);

/* order.c: renumber the vertices with map[v] != NONE (in: any value but NONE) 0..n-1 along
 * a Morton curve of their coordinates; *nfree = n. */
svam_status svam__morton_number(svam_ctx *ctx, const svam_tetmesh *m, uint32_t *map,
                                size_t *nfree);

/* ---- preconditioners (ic0.c, amg.c, amg_cycle.c) -------------------------------- */
typedef struct svam__amg svam__amg;
svam_status svam__amg_setup(svam_ctx *ctx, svam__team *team, const svam_csr *A,
                            svam__amg **out);
void svam__amg_free(svam_ctx *ctx, svam__amg *amg);
/* z = B r for the V-cycle operator B (symmetric positive definite); returns r·z. */
double svam__amg_apply(svam__amg *amg, svam__kern *k, const double *r, double *z);
int svam__amg_levels(const svam__amg *amg);
/* Nonzero if the V-cycle reads the fine matrix's arrays (which must then stay as they
 * are); zero if it works on copies of its own. */
int svam__amg_reads_matrix(const svam__amg *amg);
double svam__amg_complexity(const svam__amg *amg);

/* IC(0) factor L (lower triangle incl. diagonal, rows sorted), applied as (L L^T)^{-1}. */
typedef struct svam__ic0 {
    svam_csr L;      /* n rows, lower pattern of A */
    double shift;    /* diagonal shift used (0 = none) */
} svam__ic0;
/* Returns SVAM_OK, SVAM_E_NOMEM, or SVAM_E_NOT_CONVERGED when every shift broke down. */
svam_status svam__ic0_setup(svam_ctx *ctx, const svam_csr *A, svam__ic0 *ic);
void svam__ic0_apply(const svam__ic0 *ic, const double *r, double *z);
void svam__ic0_free(svam_ctx *ctx, svam__ic0 *ic);

/* Wall clock in seconds (monotonic). */
double svam__now(void);

#endif
