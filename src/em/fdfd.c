/* em/fdfd.c — the finite-volume frequency-domain operator −∇·(T∇H) − k0²H on a tensor
 * grid of permittivity cells, with stretched-coordinate absorbers.
 * Based on: Yee-cell FDFD for the H-out-of-plane polarisation written as cell-centred
 * finite volumes (harmonic face averages, exact for interfaces on faces); stretched
 * coordinates (Chew & Weedon 1994) as complex cell widths with a cubic profile; a
 * symmetric corner stencil for the mixed term of an anisotropic tensor. */
#include "em/internal.h"
#include <math.h>
#include <string.h>

#define EM_PI 3.14159265358979323846
/* Normal-incidence round-trip reflection the absorber's profile is designed for. */
#define EM_PML_REFLECTION 1e-6

void svam__em_stretched_widths(const double *e, size_t n, size_t n_lo, size_t n_hi,
                               double wavelength, em_cplx *w)
{
    double k0 = 2 * EM_PI / wavelength;
    size_t k;
    for (k = 0; k < n; k++)
        w[k] = e[k + 1] - e[k];
    /* σ(d) = σmax (d/L)³ at depth d; ∫σ over a cell in closed form. */
    if (n_lo) {
        double L = e[n_lo] - e[0], smax = 4 * log(1 / EM_PML_REFLECTION) / (2 * k0 * L);
        for (k = 0; k < n_lo; k++) {
            double d1 = (e[n_lo] - e[k + 1]) / L, d2 = (e[n_lo] - e[k]) / L;
            w[k] -= I * (smax * L / 4 * (d2 * d2 * d2 * d2 - d1 * d1 * d1 * d1));
        }
    }
    if (n_hi) {
        double L = e[n] - e[n - n_hi], smax = 4 * log(1 / EM_PML_REFLECTION) / (2 * k0 * L);
        for (k = n - n_hi; k < n; k++) {
            double d1 = (e[k] - e[n - n_hi]) / L, d2 = (e[k + 1] - e[n - n_hi]) / L;
            w[k] -= I * (smax * L / 4 * (d2 * d2 * d2 * d2 - d1 * d1 * d1 * d1));
        }
    }
}

svam_status svam__em_check_grid(svam_ctx *ctx, const svam_em_grid *g)
{
    size_t i, n;
    if (!g || !g->x_edges || !g->y_edges || !g->eps || g->nx == 0 || g->ny == 0)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: grid: missing array or empty grid");
    if (g->nx > 4096 || g->ny > ((size_t)1 << 31) / g->nx)
        return svam__fail(ctx, SVAM_E_LIMIT, "em: grid: %lu x %lu cells exceed the solver's "
                          "limits (nx <= 4096, 2^31 cells)", (unsigned long)g->nx,
                          (unsigned long)g->ny);
    if (!(g->wavelength > 0) || !isfinite(g->wavelength))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: grid: wavelength must be positive");
    if (g->pml_cells[0] + g->pml_cells[1] > g->nx || g->pml_cells[2] + g->pml_cells[3] > g->ny)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: grid: absorbers wider than the grid");
    for (i = 0; i < g->nx; i++)
        if (!(g->x_edges[i + 1] > g->x_edges[i]) || !isfinite(g->x_edges[i + 1] - g->x_edges[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: grid: x edge %lu not increasing",
                              (unsigned long)(i + 1));
    for (i = 0; i < g->ny; i++)
        if (!(g->y_edges[i + 1] > g->y_edges[i]) || !isfinite(g->y_edges[i + 1] - g->y_edges[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: grid: y edge %lu not increasing",
                              (unsigned long)(i + 1));
    n = g->nx * g->ny;
    for (i = 0; i < n; i++) {
        const double *e = g->eps + 3 * i;
        if (g->pec && g->pec[i])
            continue;
        if (!isfinite(e[0]) || !isfinite(e[1]) || !isfinite(e[2]) || !(e[0] > 0) ||
            !(e[1] > 0) || !(e[0] * e[1] - e[2] * e[2] > 0))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: grid: cell %lu (i %lu, j %lu): "
                              "permittivity (%g, %g, %g) not positive definite",
                              (unsigned long)i, (unsigned long)(i % g->nx),
                              (unsigned long)(i / g->nx), e[0], e[1], e[2]);
    }
    return SVAM_OK;
}

void svam__em_system_free(svam_ctx *ctx, em_system *s)
{
    if (!s)
        return;
    svam__free(ctx, s->d);
    svam__free(ctx, s->ex);
    svam__free(ctx, s->ey);
    svam__free(ctx, s->ep);
    svam__free(ctx, s->em);
    memset(s, 0, sizeof *s);
}

/* T = ε / det ε of a cell (zero for PEC: no flux crosses its faces). */
static void cell_t(const svam_em_grid *g, size_t c, double t[3])
{
    const double *e = g->eps + 3 * c;
    double det;
    if (g->pec && g->pec[c]) {
        t[0] = t[1] = t[2] = 0;
        return;
    }
    det = e[0] * e[1] - e[2] * e[2];
    t[0] = e[0] / det; /* multiplies ∂x∂x: 1/εyy when diagonal */
    t[1] = e[1] / det; /* multiplies ∂y∂y: 1/εxx when diagonal */
    t[2] = e[2] / det;
}

/* Series conductance of two half cells (widths w1, w2 across the face, coefficients
 * t1, t2) over a face of length a: a / (w1/(2 t1) + w2/(2 t2)); 0 if either is a wall. */
static em_cplx face(em_cplx a, em_cplx w1, double t1, em_cplx w2, double t2)
{
    if (t1 == 0 || t2 == 0)
        return 0;
    return 2 * a / (w1 / t1 + w2 / t2);
}

svam_status svam__em_assemble(svam_ctx *ctx, const svam_em_grid *g, em_system *s)
{
    size_t nx = g->nx, ny = g->ny, n = nx * ny, i, j, c;
    double k0 = 2 * EM_PI / g->wavelength, t[3], tn[3];
    em_cplx *wx, *wy;
    int has_xy = 0;
    memset(s, 0, sizeof *s);
    for (c = 0; c < n && !has_xy; c++)
        has_xy = g->eps[3 * c + 2] != 0 && !(g->pec && g->pec[c]);
    wx = (em_cplx *)svam__malloc_array(ctx, nx, sizeof *wx);
    wy = (em_cplx *)svam__malloc_array(ctx, ny, sizeof *wy);
    s->d = (em_cplx *)svam__calloc(ctx, n, sizeof *s->d);
    s->ex = (em_cplx *)svam__calloc(ctx, n, sizeof *s->ex);
    s->ey = (em_cplx *)svam__calloc(ctx, n, sizeof *s->ey);
    if (has_xy) {
        s->ep = (em_cplx *)svam__calloc(ctx, n, sizeof *s->ep);
        s->em = (em_cplx *)svam__calloc(ctx, n, sizeof *s->em);
    }
    if (!wx || !wy || !s->d || !s->ex || !s->ey || (has_xy && (!s->ep || !s->em))) {
        svam__free(ctx, wx);
        svam__free(ctx, wy);
        svam__em_system_free(ctx, s);
        return svam__nomem(ctx, "em: system");
    }
    s->nx = nx;
    s->ny = ny;
    svam__em_stretched_widths(g->x_edges, nx, g->pml_cells[0], g->pml_cells[1], g->wavelength, wx);
    svam__em_stretched_widths(g->y_edges, ny, g->pml_cells[2], g->pml_cells[3], g->wavelength, wy);
    for (j = 0; j < ny; j++) {
        for (i = 0; i < nx; i++) {
            c = j * nx + i;
            cell_t(g, c, t);
            s->d[c] -= k0 * k0 * wx[i] * wy[j];
            if (i + 1 < nx) {
                em_cplx gx;
                cell_t(g, c + 1, tn);
                gx = face(wy[j], wx[i], t[0], wx[i + 1], tn[0]);
                s->d[c] += gx;
                s->d[c + 1] += gx;
                s->ex[c] = -gx;
            }
            if (j > 0) {
                em_cplx gy;
                cell_t(g, c - nx, tn);
                gy = face(wx[i], wy[j - 1], tn[1], wy[j], t[1]);
                s->d[c] += gy;
                s->d[c - nx] += gy;
                s->ey[c] = -gy;
            }
            if (has_xy && j > 0 && i + 1 < nx) {
                /* Corner of cells a (i,j-1), b (i+1,j-1), cc (i,j), dd (i+1,j):
                 * Txy (δx v δy H + δy v δx H) with δ the corner's two-cell differences. */
                size_t a = c - nx, b = c - nx + 1, cc = c, dd = c + 1;
                double ta[3], tb[3], td[3], txy;
                cell_t(g, a, ta);
                cell_t(g, b, tb);
                cell_t(g, dd, td);
                if ((g->pec && (g->pec[a] || g->pec[b] || g->pec[cc] || g->pec[dd])))
                    continue;
                txy = 0.25 * (ta[2] + tb[2] + t[2] + td[2]) / 2;
                s->d[a] += txy;
                s->d[dd] += txy;
                s->d[b] -= txy;
                s->d[cc] -= txy;
                s->em[dd] -= txy; /* (i+1, j) with (i, j-1) */
                s->ep[cc] += txy; /* (i, j) with (i+1, j-1) */
            }
        }
    }
    svam__free(ctx, wx);
    svam__free(ctx, wy);
    return SVAM_OK;
}

void svam__em_apply(const em_system *s, const em_cplx *x, em_cplx *y)
{
    size_t nx = s->nx, ny = s->ny, i, j;
    for (j = 0; j < ny; j++) {
        for (i = 0; i < nx; i++) {
            size_t c = j * nx + i;
            em_cplx v = s->d[c] * x[c];
            if (i + 1 < nx)
                v += s->ex[c] * x[c + 1];
            if (i > 0)
                v += s->ex[c - 1] * x[c - 1];
            if (j > 0)
                v += s->ey[c] * x[c - nx];
            if (j + 1 < ny)
                v += s->ey[c + nx] * x[c + nx];
            if (s->ep) {
                if (j > 0 && i + 1 < nx)
                    v += s->ep[c] * x[c - nx + 1] ;
                if (j > 0 && i > 0)
                    v += s->em[c] * x[c - nx - 1];
                if (j + 1 < ny && i > 0)
                    v += s->ep[c + nx - 1] * x[c + nx - 1];
                if (j + 1 < ny && i + 1 < nx)
                    v += s->em[c + nx + 1] * x[c + nx + 1];
            }
            y[c] = v;
        }
    }
}

svam_status svam_em_solve(svam_ctx *ctx, const svam_em_grid *grid, const double *source,
                          double *field, svam_em_stats *stats)
{
    em_system sys;
    svam_status s;
    size_t n, c;
    em_cplx *b, *h;
    if (stats)
        memset(stats, 0, sizeof *stats);
    if (!ctx)
        return SVAM_E_INVALID_ARG;
    if (!source || !field)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: solve: source or field is NULL");
    if ((s = svam__em_check_grid(ctx, grid)) != SVAM_OK)
        return s;
    n = grid->nx * grid->ny;
    for (c = 0; c < 2 * n; c++)
        if (!isfinite(source[c]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: solve: source of cell %lu is not "
                              "finite", (unsigned long)(c / 2));
    if ((s = svam__em_assemble(ctx, grid, &sys)) != SVAM_OK)
        return s;
    b = (em_cplx *)svam__malloc_array(ctx, n, sizeof *b);
    h = (em_cplx *)svam__malloc_array(ctx, n, sizeof *h);
    if (!b || !h) {
        svam__free(ctx, b);
        svam__free(ctx, h);
        svam__em_system_free(ctx, &sys);
        return svam__nomem(ctx, "em: solve vectors");
    }
    for (c = 0; c < n; c++)
        b[c] = source[2 * c] + I * source[2 * c + 1];
    s = svam__em_solve_system(ctx, &sys, b, h, stats);
    if (s == SVAM_OK)
        for (c = 0; c < n; c++) {
            field[2 * c] = creal(h[c]);
            field[2 * c + 1] = cimag(h[c]);
        }
    svam__free(ctx, b);
    svam__free(ctx, h);
    svam__em_system_free(ctx, &sys);
    return s;
}
