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

/* Solve A h = b (b, h #(nx·ny)); h may not alias b. */
svam_status svam__em_solve_system(svam_ctx *ctx, const em_system *s, const em_cplx *b,
                                  em_cplx *h, svam_em_stats *stats);

/* Validate a grid (sizes, edges, ε); message names the defect. */
svam_status svam__em_check_grid(svam_ctx *ctx, const svam_em_grid *g);

/* Coupler parameters valid (message names the bad one). */
svam_status svam__em_check_coupler(svam_ctx *ctx, const svam_em_coupler *c);
/* The stripes of one half-gap from the core face to the centre: count, and when thick
 * is not NULL their thicknesses and materials (0 = eps1, 1 = eps2). */
size_t svam__em_gap_stripes(const svam_em_coupler *c, double *thick, int *material);

#endif
