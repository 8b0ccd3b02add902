/* em/internal.h — helpers shared by the files of the em module (not installed). */
#ifndef SVAM_EM_INTERNAL_H
#define SVAM_EM_INTERNAL_H

#include "svam/em.h"
#include "core/internal.h"
#include <complex.h>

typedef double complex em_cplx;

/* The assembled system of one grid: a complex symmetric matrix with a 9-point stencil,
 * stored by the couplings of each cell c = j·nx + i with its neighbours:
 *   d[c]  the diagonal;
 *   ex[c] with (i+1, j)   (0 in the last column);
 *   ey[c] with (i, j−1)   (0 in row 0);
 *   ep[c] with (i+1, j−1) and em[c] with (i−1, j−1) (εxy corners; NULL when none).
 * Each row j's block is tridiagonal (d, ex) and its coupling to row j−1 is tridiagonal
 * (ey, ep, em). All arrays #(nx·ny) complex, owned. */
typedef struct em_system {
    size_t nx, ny;
    em_cplx *d, *ex, *ey, *ep, *em;
} em_system;

/* Complex cell widths of the stretched coordinates: w[k] = ∫ s dx over cell k of the
 * edges e (#(n+1)), the first n_lo and last n_hi cells absorbing. */
void svam__em_stretched_widths(const double *e, size_t n, size_t n_lo, size_t n_hi,
                               double wavelength, em_cplx *w);

svam_status svam__em_assemble(svam_ctx *ctx, const svam_em_grid *g, em_system *s);
void svam__em_system_free(svam_ctx *ctx, em_system *s);

/* y = A x over the whole grid. */
void svam__em_apply(const em_system *s, const em_cplx *x, em_cplx *y);

/* y = L_j x (transpose: L_jᵀ x), L_j the coupling of row j's cells to row j−1's;
 * x, y #nx. */
void svam__em_coupling_apply(const em_system *s, size_t j, int transpose, const em_cplx *x,
                             em_cplx *y);

/* Solve A h = b (b, h #(nx·ny)); h may not alias b. */
svam_status svam__em_solve_system(svam_ctx *ctx, const em_system *s, const em_cplx *b,
                                  em_cplx *h, svam_em_stats *stats);

/* Validate a grid (sizes, edges, ε); message names the defect. */
svam_status svam__em_check_grid(svam_ctx *ctx, const svam_em_grid *g);

/* One row's transverse operator (εxy ignored): −X φ = β² W φ with −X = −K + k0² diag(w),
 * w the stretched cell widths: g[i] the conductance between cells i and i+1 (0 for the
 * last), k02w[i] = k0² w_i, wt[i] = w_i Tyy_i. For a row of a uniform guide an
 * eigenvector φ with β² = (2/hy)² sin²(β_d hy / 2) propagates as φ exp(−iβ_d y) exactly
 * in the 2D scheme. One allocation (g), owned. */
typedef struct em_row {
    size_t n;
    em_cplx *g, *k02w, *wt;
} em_row;

svam_status svam__em_row_init(svam_ctx *ctx, const svam_em_grid *g, size_t j, em_row *row);
void svam__em_row_free(svam_ctx *ctx, em_row *row);
/* The eigenpair nearest shift (β² units) by inverse iteration; phi #n, normalised to
 * φᵀWφ = 1. */
svam_status svam__em_row_mode(svam_ctx *ctx, const em_row *row, em_cplx shift, em_cplx *phi,
                              em_cplx *beta2);

/* Coupler parameters valid (message names the bad one). */
svam_status svam__em_check_coupler(svam_ctx *ctx, const svam_em_coupler *c);
/* The stripes of one half-gap from the core face to the centre: count, and when thick
 * is not NULL their thicknesses and materials (0 = eps1, 1 = eps2). */
size_t svam__em_gap_stripes(const svam_em_coupler *c, double *thick, int *material);

#endif
