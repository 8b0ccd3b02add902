/* em/modes.c — guided modes of one row of the FDFD grid (the discretised cross-section
 * of a structure invariant along y), by shifted inverse iteration.
 * Based on: the method of lines (a row's discrete operator is the exact transverse
 * operator of the 2D scheme, so its eigenvectors propagate unchanged along a uniform
 * guide) and inverse iteration with a tridiagonal LU with partial pivoting (LAPACK's
 * gtsv scheme). */
#include "em/internal.h"
#include <math.h>
#include <string.h>

/* Solve the tridiagonal system (sub lo[1..n-1], diag di, super up[0..n-2]) x = r in
 * place (r becomes x); di, lo, up are overwritten; u2 is #n scratch. 0 if singular. */
static int tridiag_solve(size_t n, em_cplx *lo, em_cplx *di, em_cplx *up, em_cplx *u2,
                         em_cplx *r)
{
    size_t i;
    for (i = 0; i + 1 < n; i++) {
        if (cabs(di[i]) >= cabs(lo[i + 1])) {
            em_cplx f;
            if (di[i] == 0)
                return 0;
            f = lo[i + 1] / di[i];
            di[i + 1] -= f * up[i];
            r[i + 1] -= f * r[i];
            u2[i] = 0;
        } else {
            em_cplx f = di[i] / lo[i + 1], t = di[i + 1], ri = r[i];
            di[i] = lo[i + 1];
            di[i + 1] = up[i] - f * t;
            up[i] = t;
            if (i + 2 < n) {
                u2[i] = up[i + 1];
                up[i + 1] = -f * up[i + 1];
            } else {
                u2[i] = 0;
            }
            r[i] = r[i + 1];
            r[i + 1] = ri - f * r[i + 1];
        }
    }
    if (di[n - 1] == 0)
        return 0;
    r[n - 1] /= di[n - 1];
    if (n > 1)
        r[n - 2] = (r[n - 2] - up[n - 2] * r[n - 1]) / di[n - 2];
    for (i = n - 2; i-- > 0;)
        r[i] = (r[i] - up[i] * r[i + 1] - u2[i] * r[i + 2]) / di[i];
    return 1;
}

svam_status svam__em_row_mode(svam_ctx *ctx, const em_row *row, em_cplx shift, em_cplx *phi,
                              em_cplx *beta2)
{
    size_t n = row->n, i, it;
    em_cplx *lo, *di, *up, *u2, *v, lam = shift, last = 0;
    svam_status st = SVAM_OK;
    lo = (em_cplx *)svam__malloc_array(ctx, 5 * n, sizeof *lo);
    if (!lo)
        return svam__nomem(ctx, "em: row mode");
    di = lo + n;
    up = di + n;
    u2 = up + n;
    v = u2 + n;
    for (i = 0; i < n; i++)
        phi[i] = 1.0 + 0.01 * (double)i / (double)n;
    for (it = 0; it < 60; it++) {
        em_cplx num = 0, den = 0, scale;
        /* (−X − σW) φ' = W φ, −X = −K + k0² diag(w) */
        for (i = 0; i < n; i++) {
            di[i] = row->k02w[i] - row->g[i] - (i > 0 ? row->g[i - 1] : 0) - shift * row->wt[i];
            lo[i] = i > 0 ? row->g[i - 1] : 0;
            up[i] = row->g[i];
            v[i] = row->wt[i] * phi[i];
        }
        if (!tridiag_solve(n, lo, di, up, u2, v)) {
            st = svam__fail(ctx, SVAM_E_NOT_CONVERGED, "em: row mode: shift is an eigenvalue");
            break;
        }
        /* normalise (unconjugated: the operator is complex symmetric) */
        for (i = 0; i < n; i++)
            den += v[i] * v[i] * row->wt[i];
        scale = 1 / csqrt(den);
        for (i = 0; i < n; i++)
            phi[i] = v[i] * scale;
        /* Rayleigh quotient φᵀ(−X)φ / φᵀWφ (= φᵀ(−X)φ after normalising) */
        for (i = 0; i < n; i++) {
            em_cplx xv = (row->k02w[i] - row->g[i] - (i > 0 ? row->g[i - 1] : 0)) * phi[i];
            if (i > 0)
                xv += row->g[i - 1] * phi[i - 1];
            if (i + 1 < n)
                xv += row->g[i] * phi[i + 1];
            num += phi[i] * xv;
        }
        lam = num;
        if (it > 2 && cabs(lam - last) <= 1e-13 * cabs(lam))
            break;
        last = lam;
    }
    svam__free(ctx, lo);
    *beta2 = lam;
    return st;
}

svam_status svam__em_row_init(svam_ctx *ctx, const svam_em_grid *g, size_t j, em_row *row)
{
    size_t nx = g->nx, i;
    double k0 = 2 * 3.14159265358979323846 / g->wavelength;
    em_cplx *w;
    memset(row, 0, sizeof *row);
    row->g = (em_cplx *)svam__malloc_array(ctx, 4 * nx, sizeof *row->g);
    if (!row->g)
        return svam__nomem(ctx, "em: row operator");
    row->n = nx;
    row->k02w = row->g + nx;
    row->wt = row->k02w + nx;
    w = row->wt + nx;
    svam__em_stretched_widths(g->x_edges, nx, g->pml_cells[0], g->pml_cells[1], g->wavelength, w);
    for (i = 0; i < nx; i++) {
        const double *e = g->eps + 3 * (j * nx + i);
        double det = e[0] * e[1] - e[2] * e[2];
        row->k02w[i] = k0 * k0 * w[i];
        row->wt[i] = w[i] * (e[1] / det);
        if (i + 1 < nx) {
            const double *en = e + 3;
            double dn = en[0] * en[1] - en[2] * en[2];
            row->g[i] = 2 / (w[i] / (e[0] / det) + w[i + 1] / (en[0] / dn));
        } else {
            row->g[i] = 0;
        }
    }
    return SVAM_OK;
}

void svam__em_row_free(svam_ctx *ctx, em_row *row)
{
    svam__free(ctx, row->g);
    memset(row, 0, sizeof *row);
}
