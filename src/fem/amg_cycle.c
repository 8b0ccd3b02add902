/* fem/amg_cycle.c — the V-cycle of the smoothed-aggregation multigrid (amg.c builds its
 * levels): block-hybrid Gauss–Seidel over the single-precision level matrices, forward
 * before and backward after the coarse correction, and the coarsest level's dense
 * Cholesky solve (or a few symmetric sweeps).
 * Based on: Baker, Falgout, Kolev & Yang 2011, "Multigrid smoothers for ultraparallel
 * computing" (hybrid Gauss–Seidel); Vaněk, Mandel & Brezina 1996 (the cycle of smoothed
 * aggregation). */
#include "fem/amg_internal.h"
#include <math.h>

/* ---- cycle ------------------------------------------------------------------------------
 * Smoother: block-hybrid Gauss–Seidel. The rows are cut into nblk fixed blocks (independent
 * of the thread count); inside a block the sweep is Gauss–Seidel, across blocks it reads
 * the values from before the sweep (xo), i.e. block Jacobi between blocks. The forward sweep
 * is M = D + L_blocks, the backward sweep M^T: pre- and post-smoothing are adjoint, and with
 * R = P^T the V-cycle is a symmetric operator (for the matrices fA it works with). */

enum amg_op { OP_FWD, OP_RES_AFTER_FWD, OP_RES, OP_BWD, OP_RESTRICT, OP_PROLONG };

typedef struct cyc_job {
    enum amg_op op;
    const amg_level *L;
    const double *b, *xc;
    double *x, *r, *bc;
    double *part; /* OP_BWD: per block, b·x after the sweep (NULL: not wanted) */
    int nthreads;
} cyc_job;

/* Forward sweep from x = 0: only the in-block entries left of the diagonal are nonzero. */
static void op_fwd(const cyc_job *j, size_t r0, size_t r1)
{
    const amg_level *L = j->L;
    const size_t *restrict rp = L->crp;
    const uint32_t *restrict col = L->ccol, *restrict lo = L->lo, *restrict dg = L->dg;
    const float *restrict fa = L->fA;
    const double *restrict b = j->b, *restrict sdinv = L->sdinv;
    double *restrict x = j->x;
    double sigma = L->sigma;
    size_t i;
    for (i = r0; i < r1; i++) {
        size_t k0 = rp[i];
        x[i] = (sigma * b[i] - fdot(fa, col, x, k0 + lo[i], k0 + dg[i])) * sdinv[i];
    }
}

/* After op_fwd the in-block lower part and the diagonal reproduce b exactly (in exact
 * arithmetic), so the residual is minus the rest of the row: about half the work. */
static void op_res_after_fwd(const cyc_job *j, size_t r0, size_t r1)
{
    const amg_level *L = j->L;
    const size_t *restrict rp = L->crp;
    const uint32_t *restrict col = L->ccol, *restrict lo = L->lo, *restrict dg = L->dg;
    const float *restrict fa = L->fA;
    const double *restrict x = j->x;
    double *restrict r = j->r;
    double is = 1.0 / L->sigma; /* a power of two: exact */
    size_t i;
    for (i = r0; i < r1; i++) {
        size_t k0 = rp[i], k1 = rp[i + 1];
        double s = fdot(fa, col, x, k0, k0 + lo[i]) + fdot(fa, col, x, k0 + dg[i] + 1, k1);
        r[i] = -s * is;
    }
}

static void op_res(const cyc_job *j, size_t r0, size_t r1)
{
    const amg_level *L = j->L;
    const size_t *restrict rp = L->crp;
    const double *restrict x = j->x, *restrict b = j->b;
    double *restrict r = j->r;
    double is = 1.0 / L->sigma;
    size_t i;
    for (i = r0; i < r1; i++)
        r[i] = b[i] - fdot(L->fA, L->ccol, x, rp[i], rp[i + 1]) * is;
}

static double op_bwd(const cyc_job *j, size_t r0, size_t r1)
{
    const amg_level *L = j->L;
    const size_t *restrict rp = L->crp;
    const uint32_t *restrict col = L->ccol, *restrict lo = L->lo, *restrict hi = L->hi;
    const float *restrict fa = L->fA;
    const double *restrict b = j->b, *restrict sdinv = L->sdinv, *restrict xo = L->xo;
    double *restrict x = j->x;
    double sigma = L->sigma;
    int cross = L->nblk > 1;
    double bx = 0.0;
    size_t i;
    for (i = r1; i-- > r0;) {
        size_t k0 = rp[i], k1 = rp[i + 1];
        double s = sigma * b[i] - fdot(fa, col, x, k0 + lo[i], k0 + hi[i]);
        if (cross)
            s -= fdot(fa, col, xo, k0, k0 + lo[i]) + fdot(fa, col, xo, k0 + hi[i], k1);
        x[i] += s * sdinv[i];
        bx += b[i] * x[i]; /* x[i] is final: the sweep moves on to earlier rows */
    }
    return bx;
}

static void op_restrict(const cyc_job *j, size_t r0, size_t r1)
{
    const svam_csr *R = &j->L->R;
    const size_t *restrict rp = R->rowptr;
    double *restrict bc = j->bc;
    size_t i;
    for (i = r0; i < r1; i++)
        bc[i] = fdot(j->L->fR, R->col, j->r, rp[i], rp[i + 1]);
}

/* x += P xc, and keep a copy in xo for the backward sweep's cross-block reads. */
static void op_prolong(const cyc_job *j, size_t r0, size_t r1)
{
    const svam_csr *P = &j->L->P;
    const size_t *restrict rp = P->rowptr;
    double *restrict x = j->x, *restrict xo = j->L->xo;
    size_t i;
    for (i = r0; i < r1; i++) {
        double v = x[i] + fdot(j->L->fP, P->col, j->xc, rp[i], rp[i + 1]);
        x[i] = v;
        xo[i] = v;
    }
}

static size_t op_rows(const cyc_job *j)
{
    return j->op == OP_RESTRICT ? j->L->R.n : j->L->A.n;
}

/* Sweeps use the level's Gauss–Seidel blocks; the other operations plain row blocks. */
static size_t op_blocks(const cyc_job *j)
{
    return j->op == OP_FWD || j->op == OP_BWD ? j->L->nblk : svam__nblocks(op_rows(j));
}

static void cyc_worker(void *arg, int tid)
{
    const cyc_job *j = (const cyc_job *)arg;
    size_t n = op_rows(j), nb = op_blocks(j), b0, b1, b;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    for (b = b0; b < b1; b++) {
        size_t r0 = n * b / nb, r1 = n * (b + 1) / nb;
        switch (j->op) {
        case OP_FWD: op_fwd(j, r0, r1); break;
        case OP_RES_AFTER_FWD: op_res_after_fwd(j, r0, r1); break;
        case OP_RES: op_res(j, r0, r1); break;
        case OP_BWD: {
            double bx = op_bwd(j, r0, r1);
            if (j->part)
                j->part[b] = bx;
            break;
        }
        case OP_RESTRICT: op_restrict(j, r0, r1); break;
        case OP_PROLONG: op_prolong(j, r0, r1); break;
        }
    }
}

static void cyc_exec(svam__team *team, cyc_job *j)
{
    j->nthreads = svam__team_size(team);
    if (j->nthreads > 1 && op_blocks(j) > 1)
        svam__team_run(team, cyc_worker, j);
    else {
        j->nthreads = 1;
        cyc_worker(j, 0);
    }
}

/* part: see cyc_job (OP_BWD only; NULL otherwise). */
static void cyc_run_part(svam__team *team, enum amg_op op, const amg_level *L,
                         const double *b, double *x, double *r, double *part)
{
    cyc_job j;
    memset(&j, 0, sizeof j);
    j.op = op;
    j.L = L;
    j.b = b;
    j.x = x;
    j.r = r;
    j.part = part;
    cyc_exec(team, &j);
}

static void cyc_run(svam__team *team, enum amg_op op, const amg_level *L, const double *b,
                    double *x, double *r)
{
    cyc_run_part(team, op, L, b, x, r, NULL);
}

static void cyc_transfer(svam__team *team, enum amg_op op, const amg_level *L, double *x,
                         const double *xc, const double *r, double *bc)
{
    cyc_job j;
    memset(&j, 0, sizeof j);
    j.op = op;
    j.L = L;
    j.x = x;
    j.xc = xc;
    j.r = (double *)r;
    j.bc = bc;
    cyc_exec(team, &j);
}

static void dense_solve(const double *c, size_t n, const double *b, double *x)
{
    size_t i, k;
    for (i = 0; i < n; i++) {
        double s = b[i];
        for (k = 0; k < i; k++)
            s -= c[i * n + k] * x[k];
        x[i] = s / c[i * n + i];
    }
    for (i = n; i-- > 0;) {
        double s = x[i];
        for (k = i + 1; k < n; k++)
            s -= c[k * n + i] * x[k];
        x[i] = s / c[i * n + i];
    }
}

/* Backward sweep on x, refreshing the cross-block snapshot first. */
static void bwd_sweep(svam__team *team, amg_level *L, const double *b, double *x)
{
    if (L->nblk > 1)
        memcpy(L->xo, x, L->A.n * sizeof(double));
    cyc_run(team, OP_BWD, L, b, x, NULL);
}

static void coarsest(svam__amg *amg, int l, const double *b, double *x)
{
    amg_level *L = &amg->lev[l];
    size_t i;
    int s;
    if (amg->chol) {
        dense_solve(amg->chol, L->A.n, b, x);
        return;
    }
    /* Too big for a dense factor: a few symmetric Gauss–Seidel iterations from zero
     * (still a symmetric operator). */
    cyc_run(amg->team, OP_FWD, L, b, x, NULL);
    bwd_sweep(amg->team, L, b, x);
    for (s = 1; s < AMG_COARSE_SWEEPS; s++) {
        double *dx = L->xo; /* free until bwd_sweep refreshes it */
        cyc_run(amg->team, OP_RES, L, b, x, L->r);
        cyc_run(amg->team, OP_FWD, L, L->r, dx, NULL);
        for (i = 0; i < L->A.n; i++)
            x[i] += dx[i];
        bwd_sweep(amg->team, L, b, x);
    }
}

/* part: NULL, or where the final backward sweep leaves its per-block b·x. */
static void vcycle(svam__amg *amg, int l, const double *b, double *x, double *part)
{
    amg_level *L = &amg->lev[l], *C;
    if (l == amg->nlev - 1) {
        coarsest(amg, l, b, x);
        return;
    }
    C = &amg->lev[l + 1];
    cyc_run(amg->team, OP_FWD, L, b, x, NULL);
    cyc_run(amg->team, OP_RES_AFTER_FWD, L, b, x, L->r);
    cyc_transfer(amg->team, OP_RESTRICT, L, NULL, NULL, L->r, C->b);
    vcycle(amg, l + 1, C->b, C->x, NULL);
    cyc_transfer(amg->team, OP_PROLONG, L, x, C->x, NULL, NULL);
    cyc_run_part(amg->team, OP_BWD, L, b, x, NULL, part);
}

/* r·z comes from the last sweep's blocks (fixed, so the sum does not depend on the
 * threads): one pass over r and z saved per iteration. */
double svam__amg_apply(svam__amg *amg, svam__kern *kn, const double *r, double *z)
{
    const amg_level *L = &amg->lev[0];
    double rz = 0.0;
    size_t b;
    if (amg->nlev == 1) {
        vcycle(amg, 0, r, z, NULL);
        return svam__dot(kn, L->A.n, r, z);
    }
    vcycle(amg, 0, r, z, amg->partial);
    for (b = 0; b < L->nblk; b++)
        rz += amg->partial[b];
    return rz;
}

