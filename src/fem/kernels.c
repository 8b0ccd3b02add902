/* fem/kernels.c — the vector and sparse-matrix kernels of PCG, split over the thread team
 * by fixed row blocks, with per-block partial sums added in block order (deterministic).
 * Based on: standard CSR sparse matrix-vector product; CG (Hestenes & Stiefel 1952). */
#include "fem/internal.h"

enum kop { K_SPMV_DOT, K_DOT, K_CG_UPDATE, K_CG_DIR, K_RESIDUAL, K_JACOBI_DOT };

typedef struct kjob {
    enum kop op;
    size_t n;
    const svam_csr *A;
    const double *x, *p, *q, *b, *dinv;
    double *y, *xo, *r;
    double alpha;
    double *partial;
} kjob;

static inline double row_dot(const svam_csr *A, size_t i, const double *x)
{
    return svam__sparse_dot(A->val, A->col, x, A->rowptr[i], A->rowptr[i + 1]);
}

static double block_op(const kjob *j, size_t lo, size_t hi)
{
    const svam_csr *A = j->A;
    const double *restrict x = j->x, *restrict p = j->p, *restrict q = j->q;
    const double *restrict b = j->b, *restrict dinv = j->dinv;
    double *restrict y = j->y, *restrict xo = j->xo, *restrict r = j->r;
    double alpha = j->alpha, s = 0.0;
    size_t i;
    switch (j->op) {
    case K_SPMV_DOT:
        for (i = lo; i < hi; i++) {
            double v = row_dot(A, i, x);
            y[i] = v;
            s += p[i] * v;
        }
        break;
    case K_DOT:
        for (i = lo; i < hi; i++)
            s += x[i] * p[i];
        break;
    case K_CG_UPDATE:
        for (i = lo; i < hi; i++) {
            double ri = r[i] - alpha * q[i];
            xo[i] += alpha * p[i];
            r[i] = ri;
            s += ri * ri;
        }
        break;
    case K_CG_DIR:
        for (i = lo; i < hi; i++)
            y[i] = x[i] + alpha * y[i];
        break;
    case K_RESIDUAL:
        for (i = lo; i < hi; i++)
            r[i] = b[i] - row_dot(A, i, x);
        break;
    case K_JACOBI_DOT:
        for (i = lo; i < hi; i++) {
            double zi = dinv[i] * x[i];
            y[i] = zi;
            s += zi * x[i];
        }
        break;
    }
    return s;
}

typedef struct krun {
    const kjob *job;
    int nthreads;
} krun;

static void kworker(void *arg, int tid)
{
    const krun *kr = (const krun *)arg;
    const kjob *j = kr->job;
    size_t nb = svam__nblocks(j->n), b0, b1, b;
    svam__team_range(nb, tid, kr->nthreads, &b0, &b1);
    for (b = b0; b < b1; b++) {
        size_t lo = b * SVAM__BLOCK, hi = lo + SVAM__BLOCK;
        if (hi > j->n)
            hi = j->n;
        j->partial[b] = block_op(j, lo, hi);
    }
}

/* Small vectors run on the caller alone: waking the team costs more than the work. */
static double krun_job(svam__kern *k, kjob *j)
{
    size_t nb = svam__nblocks(j->n), b;
    double s = 0.0;
    krun kr;
    j->partial = k->partial;
    kr.job = j;
    kr.nthreads = svam__team_size(k->team);
    if (nb < 2 || kr.nthreads == 1) {
        kr.nthreads = 1;
        kworker(&kr, 0);
    } else {
        svam__team_run(k->team, kworker, &kr);
    }
    for (b = 0; b < nb; b++)
        s += k->partial[b];
    return s;
}

static kjob kjob_make(enum kop op, size_t n)
{
    kjob j;
    memset(&j, 0, sizeof j);
    j.op = op;
    j.n = n;
    return j;
}

double svam__spmv_dot(svam__kern *k, const svam_csr *A, const double *x, double *y,
                      const double *p)
{
    kjob j = kjob_make(K_SPMV_DOT, A->n);
    j.A = A;
    j.x = x;
    j.y = y;
    j.p = p;
    return krun_job(k, &j);
}

double svam__dot(svam__kern *k, size_t n, const double *a, const double *b)
{
    kjob j = kjob_make(K_DOT, n);
    j.x = a;
    j.p = b;
    return krun_job(k, &j);
}

double svam__cg_update(svam__kern *k, size_t n, double alpha, const double *p, double *x,
                       const double *q, double *r)
{
    kjob j = kjob_make(K_CG_UPDATE, n);
    j.alpha = alpha;
    j.p = p;
    j.xo = x;
    j.q = q;
    j.r = r;
    return krun_job(k, &j);
}

void svam__cg_direction(svam__kern *k, size_t n, double beta, const double *z, double *p)
{
    kjob j = kjob_make(K_CG_DIR, n);
    j.alpha = beta;
    j.x = z;
    j.y = p;
    krun_job(k, &j);
}

void svam__residual(svam__kern *k, const svam_csr *A, const double *b, const double *x,
                    double *r)
{
    kjob j = kjob_make(K_RESIDUAL, A->n);
    j.A = A;
    j.b = b;
    j.x = x;
    j.r = r;
    krun_job(k, &j);
}

double svam__jacobi_dot(svam__kern *k, size_t n, const double *dinv, const double *r,
                        double *z)
{
    kjob j = kjob_make(K_JACOBI_DOT, n);
    j.dinv = dinv;
    j.x = r;
    j.y = z;
    return krun_job(k, &j);
}
