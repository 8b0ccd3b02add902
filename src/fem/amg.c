/* fem/amg.c — smoothed-aggregation algebraic multigrid used as a PCG preconditioner:
 * greedy aggregation on the strength graph, Jacobi-smoothed prolongator, Galerkin coarse
 * operators, and a V-cycle with block-hybrid Gauss–Seidel (forward before, backward after
 * the coarse correction, so the cycle is a symmetric operator) and a dense Cholesky solve
 * on the coarsest level.
 * Based on: Vaněk, Mandel & Brezina 1996, "Algebraic multigrid by smoothed aggregation for
 * second and fourth order elliptic problems"; Baker, Falgout, Kolev & Yang 2011,
 * "Multigrid smoothers for ultraparallel computing" (hybrid Gauss–Seidel). */
#include "fem/internal.h"
#include <math.h>

#define AMG_MAX_LEVELS 12
#define AMG_COARSE_DIRECT 600 /* dense Cholesky at or below this size */
#define AMG_MAX_GS_BLOCKS 8
#define AMG_COARSE_SWEEPS 4   /* symmetric sweeps when the coarsest level is too big */

typedef struct amg_level {
    svam_csr A;      /* level operator; level 0 borrows the caller's arrays */
    svam_csr P;      /* n × nc prolongator (not on the last level) */
    svam_csr R;      /* nc × n, R = P^T */
    double *dinv;    /* n */
    double *x, *b, *r, *xo; /* n each (x, b unused on level 0: caller's vectors) */
    size_t nblk;     /* Gauss–Seidel blocks */
} amg_level;

struct svam__amg {
    int nlev;
    amg_level lev[AMG_MAX_LEVELS];
    double *chol;    /* dense lower Cholesky factor of the coarsest operator, or NULL */
    size_t nnz_total;
    svam__team *team;
};

/* ---- aggregation ------------------------------------------------------------------------ */

static int strong(const svam_csr *A, const double *dinv, size_t i, size_t k, double theta)
{
    uint32_t j = A->col[k];
    double a = A->val[k];
    return j != i && a * a * dinv[i] * dinv[j] >= theta * theta;
}

/* Pass 1: an aggregate for every node whose strong neighbours are all free. */
static size_t aggregate_pass1(const svam_csr *A, const double *dinv, double theta,
                              uint32_t *agg)
{
    size_t i, k, na = 0;
    for (i = 0; i < A->n; i++) {
        int ok = agg[i] == SVAM__NONE;
        for (k = A->rowptr[i]; ok && k < A->rowptr[i + 1]; k++)
            if (strong(A, dinv, i, k, theta) && agg[A->col[k]] != SVAM__NONE)
                ok = 0;
        if (!ok)
            continue;
        agg[i] = (uint32_t)na;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            if (strong(A, dinv, i, k, theta))
                agg[A->col[k]] = (uint32_t)na;
        na++;
    }
    return na;
}

/* Pass 2: join the aggregate of the strongest neighbour aggregated in pass 1. */
static void aggregate_pass2(const svam_csr *A, const double *dinv, double theta,
                            uint32_t *agg, uint32_t *tmp)
{
    size_t i, k;
    for (i = 0; i < A->n; i++) {
        double best = -1.0;
        tmp[i] = agg[i];
        if (agg[i] != SVAM__NONE)
            continue;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
            uint32_t j = A->col[k];
            double s = fabs(A->val[k]) * sqrt(dinv[j]);
            if (strong(A, dinv, i, k, theta) && agg[j] != SVAM__NONE && s > best) {
                best = s;
                tmp[i] = agg[j];
            }
        }
    }
    memcpy(agg, tmp, A->n * sizeof(uint32_t));
}

/* Pass 3: what is left forms aggregates with its free strong neighbours. */
static size_t aggregate_pass3(const svam_csr *A, const double *dinv, double theta,
                              uint32_t *agg, size_t na)
{
    size_t i, k;
    for (i = 0; i < A->n; i++) {
        if (agg[i] != SVAM__NONE)
            continue;
        agg[i] = (uint32_t)na;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            if (strong(A, dinv, i, k, theta) && agg[A->col[k]] == SVAM__NONE)
                agg[A->col[k]] = (uint32_t)na;
        na++;
    }
    return na;
}

static svam_status aggregate(svam_ctx *ctx, const svam_csr *A, const double *dinv,
                             double theta, uint32_t *agg, size_t *nagg)
{
    size_t i, na;
    uint32_t *tmp = (uint32_t *)svam__malloc_array(ctx, A->n, sizeof(uint32_t));
    if (!tmp)
        return svam__nomem(ctx, "AMG aggregation");
    for (i = 0; i < A->n; i++)
        agg[i] = SVAM__NONE;
    na = aggregate_pass1(A, dinv, theta, agg);
    aggregate_pass2(A, dinv, theta, agg, tmp);
    *nagg = aggregate_pass3(A, dinv, theta, agg, na);
    svam__free(ctx, tmp);
    return SVAM_OK;
}

/* ---- prolongator and coarse operator --------------------------------------------------- */

/* Gershgorin bound of the spectral radius of D^{-1} A. */
static double rho_bound(const svam_csr *A, const double *dinv)
{
    size_t i, k;
    double rho = 0.0;
    for (i = 0; i < A->n; i++) {
        double s = 0.0;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            s += fabs(A->val[k]);
        if (s * dinv[i] > rho)
            rho = s * dinv[i];
    }
    return rho;
}

/* P = (I - ω D^{-1} A) P0 with P0 the aggregate indicator, ω = 4 / (3 ρ). */
static svam_status smoothed_prolongator(svam_ctx *ctx, svam__team *team, const svam_csr *A,
                                        const double *dinv, const uint32_t *agg, size_t nagg,
                                        svam_csr *P)
{
    svam_csr S, P0;
    size_t i, k;
    double omega = 4.0 / (3.0 * rho_bound(A, dinv));
    svam_status st = svam__csr_alloc(ctx, A->n, A->nnz, &S);
    if (st)
        return st;
    st = svam__csr_alloc(ctx, A->n, A->n, &P0);
    if (st) {
        svam_csr_free(ctx, &S);
        return st;
    }
    memcpy(S.rowptr, A->rowptr, (A->n + 1) * sizeof(size_t));
    memcpy(S.col, A->col, A->nnz * sizeof(uint32_t));
    for (i = 0; i < A->n; i++) {
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            S.val[k] = (A->col[k] == i ? 1.0 : 0.0) - omega * dinv[i] * A->val[k];
        P0.rowptr[i + 1] = i + 1;
        P0.col[i] = agg[i];
        P0.val[i] = 1.0;
    }
    st = svam__csr_matmul(ctx, team, &S, A->n, &P0, nagg, P);
    svam_csr_free(ctx, &S);
    svam_csr_free(ctx, &P0);
    return st;
}

static svam_status galerkin(svam_ctx *ctx, svam__team *team, amg_level *f, size_t nc,
                            svam_csr *Ac)
{
    svam_csr AP;
    svam_status st = svam__csr_transpose(ctx, &f->P, f->A.n, nc, &f->R);
    if (st)
        return st;
    st = svam__csr_matmul(ctx, team, &f->A, f->A.n, &f->P, nc, &AP);
    if (st)
        return st;
    st = svam__csr_matmul(ctx, team, &f->R, nc, &AP, nc, Ac);
    svam_csr_free(ctx, &AP);
    return st;
}

/* ---- levels -------------------------------------------------------------------------- */

static svam_status level_vectors(svam_ctx *ctx, amg_level *L, int first)
{
    size_t n = L->A.n ? L->A.n : 1;
    svam_status st = svam__inv_diag(ctx, &L->A, &L->dinv);
    if (st)
        return st;
    L->r = (double *)svam__malloc_array(ctx, n, sizeof(double));
    L->xo = (double *)svam__malloc_array(ctx, n, sizeof(double));
    if (!first) {
        L->x = (double *)svam__malloc_array(ctx, n, sizeof(double));
        L->b = (double *)svam__malloc_array(ctx, n, sizeof(double));
    }
    if (!L->r || !L->xo || (!first && (!L->x || !L->b)))
        return svam__nomem(ctx, "AMG level vectors");
    L->nblk = L->A.n / SVAM__BLOCK;
    if (L->nblk > AMG_MAX_GS_BLOCKS)
        L->nblk = AMG_MAX_GS_BLOCKS;
    if (L->nblk < 1)
        L->nblk = 1;
    return SVAM_OK;
}

static svam_status dense_cholesky(svam_ctx *ctx, const svam_csr *A, double **out)
{
    size_t n = A->n, i, j, k;
    double *c = (double *)svam__calloc(ctx, n > 0 ? n * n : 1, sizeof(double));
    *out = NULL;
    if (!c)
        return svam__nomem(ctx, "AMG coarse solver");
    for (i = 0; i < n; i++)
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            c[i * n + A->col[k]] += A->val[k];
    for (j = 0; j < n; j++) {
        double d = c[j * n + j];
        for (k = 0; k < j; k++)
            d -= c[j * n + k] * c[j * n + k];
        if (!(d > 1e-14 * c[j * n + j]) || !isfinite(d)) {
            svam__free(ctx, c);
            return svam__fail(ctx, SVAM_E_INTERNAL,
                              "AMG: coarsest operator not positive definite at row %lu "
                              "(is every part of the mesh tied to a Dirichlet vertex?)",
                              (unsigned long)j);
        }
        d = sqrt(d);
        c[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double s = c[i * n + j];
            for (k = 0; k < j; k++)
                s -= c[i * n + k] * c[j * n + k];
            c[i * n + j] = s / d;
        }
    }
    *out = c;
    return SVAM_OK;
}

static int coarsening_done(const svam_csr *A, size_t nc, int lev)
{
    return nc == 0 || nc >= A->n || (double)nc > 0.8 * (double)A->n ||
           lev + 1 >= AMG_MAX_LEVELS;
}

/* Build level lev+1 from level lev; *stop = 1 when lev is to be the coarsest. */
static svam_status add_level(svam_ctx *ctx, svam__amg *amg, int lev, int *stop)
{
    amg_level *f = &amg->lev[lev], *c = &amg->lev[lev + 1];
    size_t nagg = 0;
    double theta = 0.08 * pow(0.5, lev);
    uint32_t *agg = (uint32_t *)svam__malloc_array(ctx, f->A.n, sizeof(uint32_t));
    svam_status st;
    *stop = 0;
    if (!agg)
        return svam__nomem(ctx, "AMG aggregation");
    st = aggregate(ctx, &f->A, f->dinv, theta, agg, &nagg);
    if (!st && coarsening_done(&f->A, nagg, lev)) {
        *stop = 1;
        svam__free(ctx, agg);
        return SVAM_OK;
    }
    if (!st)
        st = smoothed_prolongator(ctx, amg->team, &f->A, f->dinv, agg, nagg, &f->P);
    svam__free(ctx, agg);
    if (!st)
        st = galerkin(ctx, amg->team, f, nagg, &c->A);
    if (!st) {
        amg->nlev = lev + 2; /* so that free() releases level lev+1 whatever happens next */
        st = level_vectors(ctx, c, 0);
    }
    return st;
}

svam_status svam__amg_setup(svam_ctx *ctx, svam__team *team, const svam_csr *A,
                            svam__amg **out)
{
    svam__amg *amg = (svam__amg *)svam__calloc(ctx, 1, sizeof *amg);
    svam_status st;
    int lev, stop = 0;
    *out = NULL;
    if (!amg)
        return svam__nomem(ctx, "AMG hierarchy");
    amg->team = team;
    amg->lev[0].A = *A;
    amg->nlev = 1;
    st = level_vectors(ctx, &amg->lev[0], 1);
    for (lev = 0; !st && !stop && amg->lev[lev].A.n > AMG_COARSE_DIRECT; lev++)
        st = add_level(ctx, amg, lev, &stop);
    if (!st && amg->lev[amg->nlev - 1].A.n <= AMG_COARSE_DIRECT)
        st = dense_cholesky(ctx, &amg->lev[amg->nlev - 1].A, &amg->chol);
    if (st) {
        svam__amg_free(ctx, amg);
        return st;
    }
    for (lev = 0; lev < amg->nlev; lev++)
        amg->nnz_total += amg->lev[lev].A.nnz;
    *out = amg;
    return SVAM_OK;
}

void svam__amg_free(svam_ctx *ctx, svam__amg *amg)
{
    int l;
    if (!amg)
        return;
    for (l = 0; l < amg->nlev; l++) {
        amg_level *L = &amg->lev[l];
        if (l > 0)
            svam_csr_free(ctx, &L->A);
        svam_csr_free(ctx, &L->P);
        svam_csr_free(ctx, &L->R);
        svam__free(ctx, L->dinv);
        svam__free(ctx, L->x);
        svam__free(ctx, L->b);
        svam__free(ctx, L->r);
        svam__free(ctx, L->xo);
    }
    svam__free(ctx, amg->chol);
    svam__free(ctx, amg);
}

int svam__amg_levels(const svam__amg *amg)
{
    return amg->nlev;
}

double svam__amg_complexity(const svam__amg *amg)
{
    return amg->lev[0].A.nnz ? (double)amg->nnz_total / (double)amg->lev[0].A.nnz : 1.0;
}

/* ---- smoothing ---------------------------------------------------------------------------
 * Block-hybrid Gauss–Seidel: the rows are cut into nblk fixed blocks (independent of the
 * thread count); inside a block the sweep is Gauss–Seidel, across blocks it reads the
 * values from before the sweep (xo), i.e. block Jacobi between blocks. The forward sweep
 * is M = D + L_blocks, the backward sweep M^T: pre- and post-smoothing are adjoint. */

typedef struct gs_job {
    const amg_level *L;
    const double *b;
    double *x;
    const double *xo; /* NULL: x was zero before the sweep */
    int backward, nthreads;
} gs_job;

static void gs_forward_block(const gs_job *j, size_t lo, size_t hi)
{
    const svam_csr *A = &j->L->A;
    const double *dinv = j->L->dinv;
    size_t i, k;
    for (i = lo; i < hi; i++)
        j->x[i] = 0.0;
    for (i = lo; i < hi; i++) {
        double s = j->b[i];
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
            size_t c = A->col[k];
            if (c - lo < hi - lo)
                s -= A->val[k] * j->x[c];
        }
        j->x[i] = s * dinv[i];
    }
}

static void gs_backward_block(const gs_job *j, size_t lo, size_t hi)
{
    const svam_csr *A = &j->L->A;
    const double *dinv = j->L->dinv;
    size_t i, k;
    for (i = hi; i-- > lo;) {
        double s = j->b[i];
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
            size_t c = A->col[k];
            s -= A->val[k] * (c - lo < hi - lo ? j->x[c] : j->xo[c]);
        }
        j->x[i] += s * dinv[i];
    }
}

static void gs_worker(void *arg, int tid)
{
    const gs_job *j = (const gs_job *)arg;
    size_t nb = j->L->nblk, n = j->L->A.n, b0, b1, b;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    for (b = b0; b < b1; b++) {
        size_t lo = n * b / nb, hi = n * (b + 1) / nb;
        if (j->backward)
            gs_backward_block(j, lo, hi);
        else
            gs_forward_block(j, lo, hi);
    }
}

static void gs_sweep(svam__team *team, const amg_level *L, const double *b, double *x,
                     int backward)
{
    gs_job j;
    j.L = L;
    j.b = b;
    j.x = x;
    j.xo = L->xo;
    j.backward = backward;
    j.nthreads = L->nblk > 1 ? svam__team_size(team) : 1;
    if (backward && L->nblk > 1)
        memcpy(L->xo, x, L->A.n * sizeof(double));
    if (j.nthreads > 1)
        svam__team_run(team, gs_worker, &j);
    else
        gs_worker(&j, 0);
}

/* ---- cycle ------------------------------------------------------------------------------ */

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

static void coarsest(svam__amg *amg, svam__kern *kn, int l, const double *b, double *x)
{
    amg_level *L = &amg->lev[l];
    int s;
    if (amg->chol) {
        dense_solve(amg->chol, L->A.n, b, x);
        return;
    }
    /* Too big for a dense factor: a few symmetric sweeps (still a symmetric operator). */
    gs_sweep(amg->team, L, b, x, 0);
    gs_sweep(amg->team, L, b, x, 1);
    for (s = 1; s < AMG_COARSE_SWEEPS; s++) {
        svam__residual(kn, &L->A, b, x, L->r);
        gs_sweep(amg->team, L, L->r, L->xo, 0);
        {
            size_t i;
            for (i = 0; i < L->A.n; i++)
                x[i] += L->xo[i];
        }
        gs_sweep(amg->team, L, b, x, 1);
    }
}

static void vcycle(svam__amg *amg, svam__kern *kn, int l, const double *b, double *x)
{
    amg_level *L = &amg->lev[l], *C;
    if (l == amg->nlev - 1) {
        coarsest(amg, kn, l, b, x);
        return;
    }
    C = &amg->lev[l + 1];
    gs_sweep(amg->team, L, b, x, 0);
    svam__residual(kn, &L->A, b, x, L->r);
    svam__spmv(kn, &L->R, L->r, C->b);
    vcycle(amg, kn, l + 1, C->b, C->x);
    svam__spmv_add(kn, &L->P, C->x, x);
    gs_sweep(amg->team, L, b, x, 1);
}

void svam__amg_apply(svam__amg *amg, svam__kern *kn, const double *r, double *z)
{
    vcycle(amg, kn, 0, r, z);
}
