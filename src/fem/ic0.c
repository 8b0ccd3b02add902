/* fem/ic0.c — incomplete Cholesky factorisation with zero fill, IC(0), and its
 * application as the preconditioner (L L^T)^{-1}, with diagonal shifts on breakdown.
 * Based on: Meijerink & van der Vorst 1977 (incomplete factorisations as CG
 * preconditioners); Manteuffel 1980 (shifted incomplete Cholesky, A + s·diag(A)). */
#include "fem/internal.h"
#include <math.h>

/* Lower triangle of A (incl. diagonal, which must end every row). */
static svam_status lower_pattern(svam_ctx *ctx, const svam_csr *A, svam_csr *L)
{
    size_t i, k, nnz = 0, d;
    svam_status st;
    for (i = 0; i < A->n; i++)
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            nnz += A->col[k] <= i;
    st = svam__csr_alloc(ctx, A->n, nnz, L);
    if (st)
        return st;
    d = 0;
    for (i = 0; i < A->n; i++) {
        uint32_t prev = 0;
        int first = 1;
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
            if (A->col[k] > i)
                continue;
            if (!first && A->col[k] <= prev) {
                svam_csr_free(ctx, L);
                return svam__fail(ctx, SVAM_E_INVALID_ARG,
                                  "IC(0): row %lu of the matrix is not sorted", (unsigned long)i);
            }
            prev = A->col[k];
            first = 0;
            L->col[d++] = A->col[k];
        }
        L->rowptr[i + 1] = d;
        if (d == L->rowptr[i] || L->col[d - 1] != i) {
            svam_csr_free(ctx, L);
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "IC(0): row %lu of the matrix has no diagonal entry",
                              (unsigned long)i);
        }
    }
    return SVAM_OK;
}

/* Copy the lower values of A into L, scaling the diagonal by (1 + shift). */
static void load_values(const svam_csr *A, svam_csr *L, double shift)
{
    size_t i, k, d = 0;
    for (i = 0; i < A->n; i++)
        for (k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
            if (A->col[k] > i)
                continue;
            L->val[d++] = A->col[k] == i ? A->val[k] * (1.0 + shift) : A->val[k];
        }
}

/* Row-by-row factorisation; where[c] = slot of column c in the current row, or NONE.
 * Returns the first row with a non-positive pivot, or n on success. */
static size_t factor(svam_csr *L, size_t *where)
{
    size_t i, k, m, n = L->n;
    for (i = 0; i < n; i++)
        where[i] = (size_t)-1;
    for (i = 0; i < n; i++) {
        size_t ri = L->rowptr[i], di = L->rowptr[i + 1] - 1;
        double s;
        for (k = ri; k <= di; k++)
            where[L->col[k]] = k;
        for (k = ri; k < di; k++) {
            uint32_t j = L->col[k];
            size_t dj = L->rowptr[j + 1] - 1;
            double v = L->val[k];
            for (m = L->rowptr[j]; m < dj; m++) {
                size_t w = where[L->col[m]];
                if (w != (size_t)-1)
                    v -= L->val[w] * L->val[m];
            }
            L->val[k] = v / L->val[dj];
        }
        s = L->val[di];
        for (k = ri; k < di; k++)
            s -= L->val[k] * L->val[k];
        for (k = ri; k <= di; k++)
            where[L->col[k]] = (size_t)-1;
        if (!(s > 0.0) || !isfinite(s))
            return i;
        L->val[di] = sqrt(s);
    }
    return n;
}

svam_status svam__ic0_setup(svam_ctx *ctx, const svam_csr *A, svam__ic0 *ic)
{
    static const double shifts[4] = {0.0, 1e-3, 1e-2, 1e-1};
    size_t *where, bad = 0;
    int s;
    svam_status st;
    memset(ic, 0, sizeof *ic);
    st = lower_pattern(ctx, A, &ic->L);
    if (st)
        return st;
    where = (size_t *)svam__malloc_array(ctx, A->n ? A->n : 1, sizeof(size_t));
    if (!where) {
        svam_csr_free(ctx, &ic->L);
        return svam__nomem(ctx, "IC(0) factorisation");
    }
    for (s = 0; s < 4; s++) {
        load_values(A, &ic->L, shifts[s]);
        bad = factor(&ic->L, where);
        if (bad == A->n) {
            ic->shift = shifts[s];
            svam__free(ctx, where);
            return SVAM_OK;
        }
    }
    svam__free(ctx, where);
    svam_csr_free(ctx, &ic->L);
    return svam__fail(ctx, SVAM_E_NOT_CONVERGED,
                      "IC(0) broke down at row %lu even with a diagonal shift of 0.1",
                      (unsigned long)bad);
}

void svam__ic0_apply(const svam__ic0 *ic, const double *r, double *z)
{
    const svam_csr *L = &ic->L;
    size_t i, k, n = L->n;
    for (i = 0; i < n; i++) {
        size_t di = L->rowptr[i + 1] - 1;
        double s = r[i];
        for (k = L->rowptr[i]; k < di; k++)
            s -= L->val[k] * z[L->col[k]];
        z[i] = s / L->val[di];
    }
    for (i = n; i-- > 0;) {
        size_t di = L->rowptr[i + 1] - 1;
        double zi = z[i] / L->val[di];
        z[i] = zi;
        for (k = L->rowptr[i]; k < di; k++)
            z[L->col[k]] -= L->val[k] * zi;
    }
}

void svam__ic0_free(svam_ctx *ctx, svam__ic0 *ic)
{
    svam_csr_free(ctx, &ic->L);
    ic->shift = 0.0;
}
