/* fem/csr.c — compressed sparse row storage: allocation, transpose, product, diagonal.
 * Based on: Gustavson 1978, "Two fast algorithms for sparse matrices: multiplication and
 * permuted transposition" (row-wise product with a dense marker; counting transpose). */
#include "fem/internal.h"
#include <math.h>

svam_status svam__csr_alloc(svam_ctx *ctx, size_t n, size_t nnz, svam_csr *A)
{
    memset(A, 0, sizeof *A);
    A->rowptr = (size_t *)svam__calloc(ctx, n + 1, sizeof(size_t));
    A->col = (uint32_t *)svam__malloc_array(ctx, nnz, sizeof(uint32_t));
    A->val = (double *)svam__malloc_array(ctx, nnz, sizeof(double));
    if (!A->rowptr || !A->col || !A->val) {
        svam_csr_free(ctx, A);
        return svam__nomem(ctx, "sparse matrix");
    }
    A->n = n;
    A->nnz = nnz;
    return SVAM_OK;
}

void svam_csr_free(svam_ctx *ctx, svam_csr *A)
{
    if (!A)
        return;
    svam__free(ctx, A->rowptr);
    svam__free(ctx, A->col);
    svam__free(ctx, A->val);
    memset(A, 0, sizeof *A);
}

void svam_csr_mul(const svam_csr *A, const double *x, double *y)
{
    size_t i, k;
    for (i = 0; i < A->n; i++) {
        double s = 0.0;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            s += A->val[k] * x[A->col[k]];
        y[i] = s;
    }
}

/* Transpose in two parallel passes over fixed row ranges: each member counts its own
 * entries per column, then scatters them at offsets that put the members' rows in order,
 * so the result is the sequential one whatever the number of threads. */
typedef struct tr_job {
    const svam_csr *A;
    svam_csr *At;
    size_t m, ncols;
    size_t *next; /* nthreads × ncols: pass 0 counts, pass 1 next slot */
    int pass, nthreads;
} tr_job;

static void tr_worker(void *arg, int tid)
{
    const tr_job *j = (const tr_job *)arg;
    const size_t *restrict rp = j->A->rowptr;
    const uint32_t *restrict col = j->A->col;
    size_t *restrict next = j->next + (size_t)tid * j->ncols;
    size_t i, k, nb = svam__nblocks(j->m), b0, b1, r0, r1;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    r0 = b0 * SVAM__BLOCK;
    r1 = b1 * SVAM__BLOCK < j->m ? b1 * SVAM__BLOCK : j->m;
    if (j->pass == 0) {
        memset(next, 0, j->ncols * sizeof(size_t));
        for (k = rp[r0]; k < rp[r1]; k++)
            next[col[k]]++;
        return;
    }
    for (i = r0; i < r1; i++)
        for (k = rp[i]; k < rp[i + 1]; k++) {
            size_t d = next[col[k]]++;
            j->At->col[d] = (uint32_t)i;
            j->At->val[d] = j->A->val[k];
        }
}

svam_status svam__csr_transpose(svam_ctx *ctx, svam__team *team, const svam_csr *A, size_t m,
                                size_t ncols, svam_csr *At)
{
    size_t c, nnz = A->rowptr[m], pos = 0;
    int t;
    tr_job j;
    svam_status st = svam__csr_alloc(ctx, ncols, nnz, At);
    if (st)
        return st;
    j.A = A;
    j.At = At;
    j.m = m;
    j.ncols = ncols;
    j.nthreads = m > SVAM__BLOCK ? svam__team_size(team) : 1;
    j.next = (size_t *)svam__malloc_array(ctx, (size_t)j.nthreads * ncols + 1, sizeof(size_t));
    if (!j.next) {
        svam_csr_free(ctx, At);
        return svam__nomem(ctx, "matrix transpose");
    }
    j.pass = 0;
    if (j.nthreads > 1)
        svam__team_run(team, tr_worker, &j);
    else
        tr_worker(&j, 0);
    for (c = 0; c < ncols; c++) {
        At->rowptr[c] = pos;
        for (t = 0; t < j.nthreads; t++) {
            size_t *cnt = j.next + (size_t)t * ncols + c, here = *cnt;
            *cnt = pos;
            pos += here;
        }
    }
    At->rowptr[ncols] = pos;
    j.pass = 1;
    if (j.nthreads > 1)
        svam__team_run(team, tr_worker, &j);
    else
        tr_worker(&j, 0);
    svam__free(ctx, j.next);
    return SVAM_OK;
}

typedef struct mm_job {
    const svam_csr *A, *B;
    svam_csr *C;
    size_t m, ncols;
    uint32_t *mark; /* nthreads × ncols: last row that touched the column */
    double *acc;   /* nthreads × ncols: dense row accumulator (pass 1) */
    uint32_t *list; /* nthreads × (ncols + 1): the row's columns (one spare slot) */
    size_t *count;
    int pass, nthreads;
} mm_job;

/* Both passes are branch-free in the inner loop: whether a column is new to the row is
 * unpredictable, and a mispredicted branch per product costs more than the product. */
static void mm_count_row(const mm_job *j, size_t i, uint32_t *restrict mark)
{
    const size_t *restrict arp = j->A->rowptr, *restrict brp = j->B->rowptr;
    const uint32_t *restrict acol = j->A->col, *restrict bcol = j->B->col;
    const double *restrict aval = j->A->val;
    size_t ka, kb, c = 0;
    for (ka = arp[i]; ka < arp[i + 1]; ka++) {
        size_t r = acol[ka];
        if (aval[ka] == 0.0)
            continue;
        for (kb = brp[r]; kb < brp[r + 1]; kb++) {
            uint32_t col = bcol[kb];
            c += mark[col] != (uint32_t)i;
            mark[col] = (uint32_t)i;
        }
    }
    j->count[i] = c;
}

/* Columns appear in C in the order of their first product: deterministic. Exact zeros of
 * A are skipped: they add nothing to any sum, and on grids they are half of the entries. */
static void mm_fill_row(const mm_job *j, size_t i, uint32_t *restrict mark,
                        double *restrict acc, uint32_t *restrict out)
{
    const size_t *restrict arp = j->A->rowptr, *restrict brp = j->B->rowptr;
    const uint32_t *restrict acol = j->A->col, *restrict bcol = j->B->col;
    const double *restrict aval = j->A->val, *restrict bval = j->B->val;
    size_t ka, kb, start = j->C->rowptr[i], len = 0, q;
    uint32_t *restrict ccol = j->C->col + start;
    double *restrict cval = j->C->val + start;
    for (ka = arp[i]; ka < arp[i + 1]; ka++) {
        size_t r = acol[ka];
        double a = aval[ka];
        if (a == 0.0)
            continue;
        for (kb = brp[r]; kb < brp[r + 1]; kb++) {
            uint32_t col = bcol[kb];
            acc[col] += a * bval[kb];
            out[len] = col;
            len += mark[col] != (uint32_t)i;
            mark[col] = (uint32_t)i;
        }
    }
    for (q = 0; q < len; q++) {
        ccol[q] = out[q];
        cval[q] = acc[out[q]];
        acc[out[q]] = 0.0;
    }
}

static void mm_worker(void *arg, int tid)
{
    const mm_job *j = (const mm_job *)arg;
    uint32_t *mark = j->mark + (size_t)tid * j->ncols;
    double *acc = j->acc + (size_t)tid * j->ncols;
    uint32_t *list = j->list + (size_t)tid * (j->ncols + 1);
    size_t nb = svam__nblocks(j->m), b0, b1, i, k;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    for (k = 0; k < j->ncols; k++) {
        mark[k] = SVAM__NONE; /* never a row index: rows < 2^32 - 1 */
        acc[k] = 0.0;
    }
    for (i = b0 * SVAM__BLOCK; i < b1 * SVAM__BLOCK && i < j->m; i++) {
        if (j->pass == 0)
            mm_count_row(j, i, mark);
        else
            mm_fill_row(j, i, mark, acc, list);
    }
}

svam_status svam__csr_matmul(svam_ctx *ctx, svam__team *team, const svam_csr *A, size_t m,
                             const svam_csr *B, size_t ncols, svam_csr *C)
{
    mm_job j;
    size_t i, nnz = 0;
    svam_status st;
    memset(C, 0, sizeof *C);
    memset(&j, 0, sizeof j);
    j.A = A;
    j.B = B;
    j.C = C;
    j.m = m;
    j.ncols = ncols;
    j.nthreads = svam__team_size(team);
    j.mark = (uint32_t *)svam__malloc_array(ctx, (size_t)j.nthreads * (ncols ? ncols : 1),
                                            sizeof(uint32_t));
    j.acc = (double *)svam__malloc_array(ctx, (size_t)j.nthreads * (ncols ? ncols : 1),
                                         sizeof(double));
    j.list = (uint32_t *)svam__malloc_array(ctx, (size_t)j.nthreads * (ncols + 1),
                                            sizeof(uint32_t));
    j.count = (size_t *)svam__malloc_array(ctx, m + 1, sizeof(size_t));
    if (!j.mark || !j.count || !j.acc || !j.list) {
        svam__free(ctx, j.list);
        svam__free(ctx, j.mark);
        svam__free(ctx, j.acc);
        svam__free(ctx, j.count);
        return svam__nomem(ctx, "sparse matrix product");
    }
    svam__team_run(team, mm_worker, &j);
    for (i = 0; i < m; i++)
        nnz += j.count[i];
    st = svam__csr_alloc(ctx, m, nnz, C);
    if (st == SVAM_OK) {
        for (i = 0; i < m; i++)
            C->rowptr[i + 1] = C->rowptr[i] + j.count[i];
        j.pass = 1;
        svam__team_run(team, mm_worker, &j);
    }
    svam__free(ctx, j.mark);
    svam__free(ctx, j.acc);
    svam__free(ctx, j.list);
    svam__free(ctx, j.count);
    return st;
}

typedef struct dz_job {
    svam_csr *A;
    size_t *kept;  /* per block */
    size_t *start; /* per block: original first entry (rowptr[r0] is rewritten by the block
                      before) */
    int nthreads;
} dz_job;

/* Each block compacts within its own stretch of the arrays (destinations never pass the
 * sources, and never leave the block); rowptr[i+1] gets the in-block end of row i. */
static void dz_worker(void *arg, int tid)
{
    const dz_job *j = (const dz_job *)arg;
    svam_csr *A = j->A;
    size_t nb = svam__nblocks(A->n), b0, b1, b;
    svam__team_range(nb, tid, j->nthreads, &b0, &b1);
    for (b = b0; b < b1; b++) {
        size_t r0 = b * SVAM__BLOCK, r1 = r0 + SVAM__BLOCK < A->n ? r0 + SVAM__BLOCK : A->n;
        size_t i, k, k0 = j->start[b], d = k0;
        for (i = r0; i < r1; i++) {
            size_t k1 = A->rowptr[i + 1];
            for (k = k0; k < k1; k++) {
                uint32_t c = A->col[k];
                double v = A->val[k];
                if (v != 0.0 || c == i) {
                    A->col[d] = c;
                    A->val[d++] = v;
                }
            }
            k0 = k1;
            A->rowptr[i + 1] = d;
        }
        j->kept[b] = d - j->start[b];
    }
}

svam_status svam__csr_drop_zeros(svam_ctx *ctx, svam__team *team, svam_csr *A)
{
    size_t nb = svam__nblocks(A->n), b, to = 0;
    dz_job j;
    j.A = A;
    j.nthreads = svam__team_size(team);
    j.kept = (size_t *)svam__malloc_array(ctx, 2 * nb + 1, sizeof(size_t));
    if (!j.kept)
        return svam__nomem(ctx, "matrix compaction");
    j.start = j.kept + nb;
    for (b = 0; b < nb; b++)
        j.start[b] = A->rowptr[b * SVAM__BLOCK];
    svam__team_run(team, dz_worker, &j);
    /* Close the gaps block by block, in order: each move goes left, onto data already
     * moved or dropped. */
    for (b = 0; b < nb; b++) {
        size_t r0 = b * SVAM__BLOCK, r1 = r0 + SVAM__BLOCK < A->n ? r0 + SVAM__BLOCK : A->n;
        size_t from = j.start[b], i;
        memmove(A->col + to, A->col + from, j.kept[b] * sizeof(uint32_t));
        memmove(A->val + to, A->val + from, j.kept[b] * sizeof(double));
        for (i = r0; i < r1; i++)
            A->rowptr[i + 1] = A->rowptr[i + 1] - from + to;
        to += j.kept[b];
    }
    A->nnz = to;
    svam__free(ctx, j.kept);
    return SVAM_OK;
}

svam_status svam__inv_diag(svam_ctx *ctx, const svam_csr *A, double **dinv)
{
    size_t i, k;
    double *d = (double *)svam__malloc_array(ctx, A->n ? A->n : 1, sizeof(double));
    *dinv = NULL;
    if (!d)
        return svam__nomem(ctx, "matrix diagonal");
    for (i = 0; i < A->n; i++) {
        double a = 0.0;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            if (A->col[k] == i)
                a = A->val[k];
        if (!(a > 0.0) || !isfinite(a)) {
            svam__free(ctx, d);
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "matrix row %lu: diagonal %g is not positive and finite "
                              "(the system is not SPD)", (unsigned long)i, a);
        }
        d[i] = 1.0 / a;
    }
    *dinv = d;
    return SVAM_OK;
}
