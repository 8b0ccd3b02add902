/* fem/amg_internal.h — the smoothed-aggregation multigrid's levels, shared by its setup
 * (amg.c) and its V-cycle (amg_cycle.c). */
#ifndef SVAM_FEM_AMG_INTERNAL_H
#define SVAM_FEM_AMG_INTERNAL_H

#include "fem/internal.h"

#define AMG_MAX_LEVELS 12
/* Strength threshold |a_ij| >= theta sqrt(a_ii a_jj), halved per level. 0 makes every stored
 * entry strong (even exact zeros: a Kuhn grid has a 7-point stencil in a 15-point pattern),
 * so aggregates are pattern neighbourhoods: the largest aggregates, the cheapest setup and
 * cycle for P1 Laplacians (measured: 1.11 operator complexity, 15-18 PCG iterations). */
#define AMG_THETA 0.0
#define AMG_COARSE_DIRECT 600 /* dense Cholesky at or below this size */
#define AMG_MAX_GS_BLOCKS 8   /* fixed Gauss–Seidel blocks per level (not per thread) */
#define AMG_MIN_GS_BLOCK 1024 /* rows: smaller levels are swept serially */
#define AMG_COARSE_SWEEPS 4   /* symmetric sweeps when the coarsest level is too big */
#define AMG_POWER_STEPS 6
/* Prolongator entries below this fraction of their row's largest are dropped and the rest
 * rescaled to the row's sum (constants are still interpolated exactly): fewer entries in
 * P, AP and the coarse operators for about the same convergence (measured on the jittered
 * 132k grid: P -27%, coarse operator -17%, 15 iterations either way). */
#define AMG_TRUNC 0.1     /* power steps for the prolongator smoothing weight */

typedef struct amg_level {
    svam_csr A;      /* level operator; level 0 borrows the caller's arrays */
    svam_csr P;      /* n × nc prolongator (not on the last level) */
    svam_csr R;      /* nc × n, R = P^T */
    double *dinv;    /* n */
    double *x, *b, *r, *xo; /* n each (x, b unused on level 0: caller's vectors) */
    size_t nblk;     /* Gauss–Seidel blocks */
    /* The cycle's pattern: A's, or (own_pattern) A's without its exact zeros off the
     * diagonal when they are many (a Kuhn grid stores a 7-point stencil in a 15-point
     * pattern): the sweeps then touch half the entries. */
    size_t *crp;     /* n + 1 */
    uint32_t *ccol;
    int own_pattern;
    /* Rows are sorted, so within row i the columns of i's own block form one run:
     * entries [crp+lo[i], crp+hi[i]) are in-block, crp+dg[i] is the diagonal. */
    uint32_t *lo, *dg, *hi;
    /* Single-precision copies used inside the cycle (half the memory traffic of doubles):
     * fA = sigma·A rounded to float (sigma a power of two, so that the scaling is exact and
     * the values stay far from float limits), sdinv = 1 / diag(fA); fP, fR = P, R = P^T
     * rounded, so fR is exactly fP^T and the cycle stays symmetric. */
    float *fA, *fP, *fR;
    double sigma;
    double *sdinv;
} amg_level;

struct svam__amg {
    int nlev;
    amg_level lev[AMG_MAX_LEVELS];
    double *chol;    /* dense lower Cholesky factor of the coarsest operator, or NULL */
    size_t nnz_total;
    svam__team *team;
    double *partial; /* reduction scratch for the kernels during setup */
};

/* Σ val[k]·x[col[k]] for k in [k0, k1), in four partial sums (a fixed order: the same
 * result on every run). */
static inline double fdot(const float *restrict val, const uint32_t *restrict col,
                          const double *restrict x, size_t k0, size_t k1)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    size_t k = k0;
    for (; k + 4 <= k1; k += 4) {
        s0 += (double)val[k] * x[col[k]];
        s1 += (double)val[k + 1] * x[col[k + 1]];
        s2 += (double)val[k + 2] * x[col[k + 2]];
        s3 += (double)val[k + 3] * x[col[k + 3]];
    }
    for (; k < k1; k++)
        s0 += (double)val[k] * x[col[k]];
    return (s0 + s1) + (s2 + s3);
}

#endif
