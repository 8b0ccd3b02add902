/* fem/amg.c — setup of the smoothed-aggregation algebraic multigrid used as a PCG
 * preconditioner: greedy aggregation on the strength graph, Jacobi-smoothed prolongator
 * (weight 4/(3ρ), ρ from power steps), Galerkin coarse operators, the cycle's row blocks
 * and patterns, single-precision copies of the matrices and the dense Cholesky factor of
 * the coarsest level. The V-cycle that uses them is amg_cycle.c.
 * Based on: Vaněk, Mandel & Brezina 1996, "Algebraic multigrid by smoothed aggregation for
 * second and fourth order elliptic problems"; Baker, Falgout, Kolev & Yang 2011,
 * "Multigrid smoothers for ultraparallel computing" (hybrid Gauss–Seidel). */
#include "fem/amg_internal.h"
#include <math.h>

static float to_float1(double a);
static svam_status transfer_floats(svam_ctx *ctx, amg_level *L);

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

/* One power step on the level's float matrix Af (= sigma A rounded, diagonal Df), per
 * fixed row block: w = Df^{-1} Af v and the block's partial v·Af v and v·Df v. */
typedef struct rho_job {
    const amg_level *L;
    const double *v;
    double *w, *partial;
    int nthreads;
} rho_job;

static void rho_worker(void *arg, int tid)
{
    const rho_job *j = (const rho_job *)arg;
    const amg_level *L = j->L;
    size_t n = L->A.n, nb = svam__nblocks(n), b0, b1, b, i;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    for (b = b0; b < b1; b++) {
        size_t hi = (b + 1) * SVAM__BLOCK < n ? (b + 1) * SVAM__BLOCK : n;
        double vav = 0.0, vdv = 0.0;
        for (i = b * SVAM__BLOCK; i < hi; i++) {
            double av = fdot(L->fA, L->ccol, j->v, L->crp[i], L->crp[i + 1]);
            vav += j->v[i] * av;
            vdv += j->v[i] * j->v[i] / L->sdinv[i];
            j->w[i] = av * L->sdinv[i];
        }
        j->partial[2 * b] = vav;
        j->partial[2 * b + 1] = vdv;
    }
}

/* Largest eigenvalue of D^{-1} A by a few power steps from a fixed pseudo-random start:
 * the Rayleigh quotient v·Av / v·Dv of the (A, D) pencil, a lower bound that converges.
 * Float values are plenty for a smoothing weight, and the quotient does not see sigma.
 * No normalisation: each step grows v by at most the spectral radius, a few steps cannot
 * overflow. */
static double rho_estimate(svam__kern *kn, amg_level *L)
{
    double *v = L->xo, *w = L->r, lam = 1.0;
    size_t i, b, n = L->A.n, nb = svam__nblocks(n);
    uint32_t s = 0x9E3779B9u;
    rho_job j;
    int it;
    for (i = 0; i < n; i++) {
        s = s * 1664525u + 1013904223u;
        v[i] = (double)(s >> 8) / 16777216.0 + 0.5;
    }
    j.L = L;
    j.partial = kn->partial;
    j.nthreads = nb > 1 ? svam__team_size(kn->team) : 1;
    for (it = 0; it < AMG_POWER_STEPS; it++) {
        double vav = 0.0, vdv = 0.0, *t;
        j.v = v;
        j.w = w;
        if (j.nthreads > 1)
            svam__team_run(kn->team, rho_worker, &j);
        else
            rho_worker(&j, 0);
        for (b = 0; b < nb; b++) {
            vav += j.partial[2 * b];
            vdv += j.partial[2 * b + 1];
        }
        lam = vdv > 0.0 ? vav / vdv : 1.0;
        t = v;
        v = w;
        w = t;
    }
    return lam > 0.0 && isfinite(lam) ? lam : 1.0;
}

typedef struct pj_job {
    const svam_csr *A;
    const double *dinv;
    const uint32_t *agg;
    double omega;
    size_t nagg;
    svam_csr *P;   /* pass 1: rowptr set, col/val filled */
    size_t *count; /* pass 0: entries of each row */
    uint32_t *mark; /* nthreads × nagg */
    double *acc;   /* nthreads × nagg */
    uint32_t *list; /* nthreads × (nagg + 1) */
    int pass, nthreads;
} pj_job;

/* Truncation of a row of P held in acc[list[0..len)]: returns the cut (entries must exceed
 * it in magnitude) and in *scale the factor that restores the row sum. */
static double pj_cut(const double *restrict acc, const uint32_t *restrict list, size_t len,
                     double *scale)
{
    double big = 0.0, all = 0.0, kept = 0.0, cut;
    size_t q;
    for (q = 0; q < len; q++) {
        double a = acc[list[q]];
        all += a;
        big = fabs(a) > big ? fabs(a) : big;
    }
    cut = AMG_TRUNC * big;
    for (q = 0; q < len; q++)
        kept += fabs(acc[list[q]]) > cut ? acc[list[q]] : 0.0;
    *scale = kept != 0.0 ? all / kept : 1.0;
    return cut;
}

/* Row i of P = (I - ω D^{-1} A) P0: one entry per distinct aggregate among the row's
 * columns, accumulated branch-free in a dense per-thread row, then truncated (exact zeros
 * always go: on grids half the couplings are exact zeros, and keeping them would carry
 * useless entries through P, AP and every coarse operator). Pass 0 counts, pass 1 stores:
 * no scratch as large as A. */
static void pj_row(const pj_job *j, size_t i, uint32_t *restrict mark, double *restrict acc,
                   uint32_t *restrict list)
{
    const size_t *restrict rp = j->A->rowptr;
    const uint32_t *restrict acol = j->A->col, *restrict agg = j->agg;
    const double *restrict aval = j->A->val;
    uint32_t *restrict pc = j->pass ? j->P->col + j->P->rowptr[i] : NULL;
    double *restrict pv = j->pass ? j->P->val + j->P->rowptr[i] : NULL;
    size_t k, q, len = 0, out = 0;
    double w = j->omega * j->dinv[i], scale, cut;
    for (k = rp[i]; k < rp[i + 1]; k++) {
        uint32_t c = agg[acol[k]];
        acc[c] += (acol[k] == i ? 1.0 : 0.0) - w * aval[k];
        list[len] = c;
        len += mark[c] != (uint32_t)i;
        mark[c] = (uint32_t)i;
    }
    cut = pj_cut(acc, list, len, &scale);
    for (q = 0; q < len; q++) {
        uint32_t c = list[q];
        if (fabs(acc[c]) > cut) {
            if (pv) { /* pass 1 */
                pc[out] = c;
                pv[out] = acc[c] * scale;
            }
            out++;
        }
        acc[c] = 0.0;
    }
    if (!pv)
        j->count[i] = out;
}

static void pj_worker(void *arg, int tid)
{
    const pj_job *j = (const pj_job *)arg;
    size_t nb = svam__nblocks(j->A->n), b0, b1, i;
    uint32_t *mark = j->mark + (size_t)tid * j->nagg;
    double *acc = j->acc + (size_t)tid * j->nagg;
    uint32_t *list = j->list + (size_t)tid * (j->nagg + 1);
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    for (i = 0; i < j->nagg; i++) {
        mark[i] = SVAM__NONE;
        acc[i] = 0.0;
    }
    for (i = b0 * SVAM__BLOCK; i < b1 * SVAM__BLOCK && i < j->A->n; i++)
        pj_row(j, i, mark, acc, list);
}

static svam_status smoothed_prolongator(svam_ctx *ctx, svam__kern *kn, amg_level *L,
                                        const uint32_t *agg, size_t nagg, svam_csr *P)
{
    const svam_csr *A = &L->A;
    pj_job j;
    size_t i, nnz = 0, w = (size_t)svam__team_size(kn->team) * nagg;
    svam_status st;
    memset(&j, 0, sizeof j);
    memset(P, 0, sizeof *P);
    j.A = A;
    j.dinv = L->dinv;
    j.agg = agg;
    j.omega = 4.0 / (3.0 * rho_estimate(kn, L));
    j.nthreads = svam__team_size(kn->team);
    j.P = P;
    j.count = (size_t *)svam__malloc_array(ctx, A->n + 1, sizeof(size_t));
    j.nagg = nagg;
    j.mark = (uint32_t *)svam__malloc_array(ctx, w + 1, sizeof(uint32_t));
    j.acc = (double *)svam__malloc_array(ctx, w + 1, sizeof(double));
    j.list = (uint32_t *)svam__malloc_array(ctx, w + (size_t)j.nthreads, sizeof(uint32_t));
    st = !j.count || !j.mark || !j.acc || !j.list ? svam__nomem(ctx, "AMG prolongator")
                                                  : SVAM_OK;
    if (!st) {
        svam__team_run(kn->team, pj_worker, &j);
        for (i = 0; i < A->n; i++)
            nnz += j.count[i];
        st = svam__csr_alloc(ctx, A->n, nnz, P);
    }
    if (!st) {
        for (i = 0; i < A->n; i++)
            P->rowptr[i + 1] = P->rowptr[i] + j.count[i];
        j.pass = 1;
        svam__team_run(kn->team, pj_worker, &j);
    }
    svam__free(ctx, j.count);
    svam__free(ctx, j.mark);
    svam__free(ctx, j.acc);
    svam__free(ctx, j.list);
    return st;
}

static svam_status galerkin(svam_ctx *ctx, svam__team *team, amg_level *f, size_t nc,
                            svam_csr *Ac)
{
    svam_csr AP, RAP;
    svam_status st = svam__csr_transpose(ctx, team, &f->P, f->A.n, nc, &f->R);
    if (st)
        return st;
    st = svam__csr_matmul(ctx, team, &f->A, f->A.n, &f->P, nc, &AP);
    if (st)
        return st;
    st = svam__csr_matmul(ctx, team, &f->R, nc, &AP, nc, &RAP);
    svam_csr_free(ctx, &AP);
    if (st)
        return st;
    /* The transpose of RAP (equal to it up to rounding) has sorted rows, which the
     * smoother's block runs need. */
    st = svam__csr_transpose(ctx, team, &RAP, nc, nc, Ac);
    svam_csr_free(ctx, &RAP);
    return st;
}

/* ---- levels -------------------------------------------------------------------------- */

/* Per-row setup of a level, parallel over its Gauss–Seidel blocks: diagonal, block runs
 * (pass 0), then the scaled float copy (pass 1, once sigma is known). */
typedef struct lv_job {
    amg_level *L;
    int pass, nthreads;
    size_t bad[AMG_MAX_GS_BLOCKS]; /* first defective row of each block, or (size_t)-1 */
    const char *why[AMG_MAX_GS_BLOCKS];
    double big[AMG_MAX_GS_BLOCKS]; /* largest diagonal of each block */
    size_t kept[AMG_MAX_GS_BLOCKS]; /* entries that are nonzero or diagonal */
} lv_job;

/* Pass 0: checks, the diagonal, and (in lo[i], until pass 1) the count of entries kept in
 * a compacted pattern. */
static const char *lv_row0(amg_level *L, size_t i, double *big, size_t *kept)
{
    const svam_csr *A = &L->A;
    size_t k0 = A->rowptr[i], k1 = A->rowptr[i + 1], k;
    uint32_t dg = SVAM__NONE, m = 0;
    double d;
    for (k = k0; k < k1; k++) {
        size_t c = A->col[k];
        if (k > k0 && A->col[k - 1] >= c)
            return "is not sorted";
        dg = c == i ? (uint32_t)(k - k0) : dg;
        m += A->val[k] != 0.0 || c == i;
    }
    if (dg == SVAM__NONE)
        return "has no diagonal entry";
    d = A->val[k0 + dg];
    if (!(d > 0.0) || !isfinite(d))
        return "has a diagonal that is not positive and finite";
    L->dinv[i] = 1.0 / d;
    L->lo[i] = m;
    *kept += m;
    *big = d > *big ? d : *big;
    return NULL;
}

/* Pass 1: the scaled float row in the cycle's pattern and its block runs. */
static const char *lv_row1(amg_level *L, size_t i, size_t r0, size_t r1)
{
    const svam_csr *A = &L->A;
    size_t k, base = L->crp[i];
    uint32_t lo = 0, dg = 0, hi = 0, m = 0;
    float d;
    for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
        uint32_t c = A->col[k];
        if (L->own_pattern && A->val[k] == 0.0 && c != i)
            continue;
        if (L->own_pattern) /* else ccol is A's (the caller's on level 0): only read */
            L->ccol[base + m] = c;
        L->fA[base + m] = to_float1(A->val[k] * L->sigma);
        lo = c < r0 ? m + 1 : lo;
        hi = c < r1 ? m + 1 : hi;
        dg = c == i ? m : dg;
        m++;
    }
    L->lo[i] = lo;
    L->dg[i] = dg;
    L->hi[i] = hi;
    d = L->fA[base + dg];
    if (!(d > 0.0f))
        return "has a diagonal too small next to the largest one";
    L->sdinv[i] = 1.0 / (double)d;
    return NULL;
}

static void lv_block(lv_job *j, size_t b)
{
    amg_level *L = j->L;
    size_t n = L->A.n, r0 = n * b / L->nblk, r1 = n * (b + 1) / L->nblk, i;
    j->bad[b] = (size_t)-1;
    j->big[b] = 0.0;
    j->kept[b] = 0;
    for (i = r0; i < r1; i++) {
        const char *why = j->pass == 0 ? lv_row0(L, i, &j->big[b], &j->kept[b])
                                       : lv_row1(L, i, r0, r1);
        if (why) {
            j->bad[b] = i;
            j->why[b] = why;
            return;
        }
    }
}

static void lv_worker(void *arg, int tid)
{
    lv_job *j = (lv_job *)arg;
    size_t b0, b1, b;
    svam__team_range(j->L->nblk, tid, j->nthreads, &b0, &b1);
    for (b = b0; b < b1; b++)
        lv_block(j, b);
}

/* Run one pass; the first defective row (blocks are in row order) becomes the error. */
static svam_status lv_pass(svam_ctx *ctx, svam__team *team, lv_job *j, int pass)
{
    size_t b;
    j->pass = pass;
    j->nthreads = j->L->nblk > 1 ? svam__team_size(team) : 1;
    if (j->nthreads > 1)
        svam__team_run(team, lv_worker, j);
    else
        lv_worker(j, 0);
    for (b = 0; b < j->L->nblk; b++)
        if (j->bad[b] != (size_t)-1)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "AMG: matrix row %lu %s",
                              (unsigned long)j->bad[b], j->why[b]);
    return SVAM_OK;
}

/* The cycle's own pattern when at least a quarter of the entries are exact zeros off the
 * diagonal (counts from pass 0 are in lo); otherwise it borrows A's. */
static svam_status cycle_pattern(svam_ctx *ctx, amg_level *L, size_t kept)
{
    size_t i, n = L->A.n;
    L->own_pattern = 4 * kept <= 3 * L->A.nnz;
    if (!L->own_pattern) {
        L->crp = L->A.rowptr;
        L->ccol = L->A.col;
        kept = L->A.nnz;
    } else {
        L->crp = (size_t *)svam__malloc_array(ctx, n + 1, sizeof(size_t));
        L->ccol = (uint32_t *)svam__malloc_array(ctx, kept ? kept : 1, sizeof(uint32_t));
        if (!L->crp || !L->ccol)
            return svam__nomem(ctx, "AMG level");
        L->crp[0] = 0;
        for (i = 0; i < n; i++)
            L->crp[i + 1] = L->crp[i] + L->lo[i];
    }
    L->fA = (float *)svam__malloc_array(ctx, kept ? kept : 1, sizeof(float));
    return L->fA ? SVAM_OK : svam__nomem(ctx, "AMG level");
}

static svam_status level_vectors(svam_ctx *ctx, svam__team *team, amg_level *L, int first)
{
    size_t n = L->A.n ? L->A.n : 1, b, kept = 0;
    double big = 0.0;
    lv_job j;
    int e;
    svam_status st;
    L->nblk = L->A.n / AMG_MIN_GS_BLOCK;
    if (L->nblk > AMG_MAX_GS_BLOCKS)
        L->nblk = AMG_MAX_GS_BLOCKS;
    if (L->nblk < 1)
        L->nblk = 1;
    L->dinv = (double *)svam__malloc_array(ctx, n, sizeof(double));
    L->sdinv = (double *)svam__malloc_array(ctx, n, sizeof(double));
    L->r = (double *)svam__malloc_array(ctx, n, sizeof(double));
    L->xo = (double *)svam__malloc_array(ctx, n, sizeof(double));
    L->lo = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    L->dg = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    L->hi = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    if (!first) {
        L->x = (double *)svam__malloc_array(ctx, n, sizeof(double));
        L->b = (double *)svam__malloc_array(ctx, n, sizeof(double));
    }
    if (!L->dinv || !L->sdinv || !L->r || !L->xo || !L->lo || !L->dg || !L->hi ||
        (!first && (!L->x || !L->b)))
        return svam__nomem(ctx, "AMG level");
    j.L = L;
    if ((st = lv_pass(ctx, team, &j, 0)) != SVAM_OK)
        return st;
    for (b = 0; b < L->nblk; b++) {
        big = j.big[b] > big ? j.big[b] : big;
        kept += j.kept[b];
    }
    if ((st = cycle_pattern(ctx, L, kept)) != SVAM_OK)
        return st;
    frexp(big > 0.0 ? big : 1.0, &e);
    L->sigma = ldexp(1.0, -e);
    return lv_pass(ctx, team, &j, 1);
}

static svam_status dense_cholesky(svam_ctx *ctx, const svam_csr *A, double **out)
{
    size_t n = A->n, i, j, k, nnull = 0;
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
        if (!(d > -1e-10 * c[j * n + j]) || !isfinite(d)) {
            svam__free(ctx, c);
            return svam__fail(ctx, SVAM_E_INTERNAL,
                              "AMG: coarsest operator not positive semi-definite at row %lu",
                              (unsigned long)j);
        }
        if (d <= 1e-10 * c[j * n + j]) {
            c[j * n + j] = HUGE_VAL;
            for (i = j + 1; i < n; i++)
                c[i * n + j] = 0.0;
            nnull++;
            continue;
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
    if (nnull)
        svam__log(ctx, 1, "fem: %lu null direction(s) in the coarsest AMG operator: a part of "
                  "the mesh without Dirichlet vertices gets u = 0", (unsigned long)nnull);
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
    double theta = AMG_THETA * pow(0.5, lev);
    uint32_t *agg = (uint32_t *)svam__malloc_array(ctx, f->A.n, sizeof(uint32_t));
    svam_status st;
    svam__kern kn;
    kn.team = amg->team;
    kn.partial = amg->partial;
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
        st = smoothed_prolongator(ctx, &kn, f, agg, nagg, &f->P);
    svam__free(ctx, agg);
    if (!st)
        st = galerkin(ctx, amg->team, f, nagg, &c->A);
    if (!st) {
        amg->nlev = lev + 2; /* so that free() releases level lev+1 whatever happens next */
        st = transfer_floats(ctx, f);
    }
    if (!st)
        st = level_vectors(ctx, amg->team, c, 0);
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
    /* partial: the kernels' reductions in setup (2 per row block), and the last sweep's
     * per-block r·z in the cycle. */
    amg->partial = (double *)svam__malloc_array(ctx, 2 * svam__nblocks(A->n + 1) + AMG_MAX_GS_BLOCKS,
                                             sizeof(double));
    st = amg->partial ? level_vectors(ctx, team, &amg->lev[0], 1) : svam__nomem(ctx, "AMG setup");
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
        if (L->own_pattern) {
            svam__free(ctx, L->crp);
            svam__free(ctx, L->ccol);
        }
        svam__free(ctx, L->x);
        svam__free(ctx, L->b);
        svam__free(ctx, L->r);
        svam__free(ctx, L->xo);
        svam__free(ctx, L->fA);
        svam__free(ctx, L->fP);
        svam__free(ctx, L->fR);
        svam__free(ctx, L->sdinv);
        svam__free(ctx, L->lo);
        svam__free(ctx, L->dg);
        svam__free(ctx, L->hi);
    }
    svam__free(ctx, amg->chol);
    svam__free(ctx, amg->partial);
    svam__free(ctx, amg);
}

int svam__amg_levels(const svam__amg *amg)
{
    return amg->nlev;
}

int svam__amg_reads_matrix(const svam__amg *amg)
{
    return !amg->lev[0].own_pattern;
}

double svam__amg_complexity(const svam__amg *amg)
{
    return amg->lev[0].A.nnz ? (double)amg->nnz_total / (double)amg->lev[0].A.nnz : 1.0;
}

/* ---- single-precision copies ------------------------------------------------------------ */

static float to_float1(double a)
{
    return fabs(a) < 1e-30 ? 0.0f : (float)a; /* no denormals: they are slow */
}

static float *to_float(svam_ctx *ctx, const double *v, size_t n, double scale)
{
    float *f = (float *)svam__malloc_array(ctx, n ? n : 1, sizeof(float));
    size_t k;
    if (!f)
        return NULL;
    for (k = 0; k < n; k++)
        f[k] = to_float1(v[k] * scale);
    return f;
}

static svam_status transfer_floats(svam_ctx *ctx, amg_level *L)
{
    L->fP = to_float(ctx, L->P.val, L->P.nnz, 1.0);
    L->fR = to_float(ctx, L->R.val, L->R.nnz, 1.0);
    if (!L->fP || !L->fR)
        return svam__nomem(ctx, "AMG single-precision transfers");
    return SVAM_OK;
}
