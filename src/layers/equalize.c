/* layers/equalize.c — equal layers: a monotone remap of the field in each cell so that
 * the levels k/N of the remapped field bound layers of equal mean thickness inside the
 * measured region.
 * Based on: the coarea formula (the volume between two level sets is the integral over
 * the levels of ∫ dA/|∇u|, their area ∫ |∇u| dV), the exact per-tet distribution of a
 * linear function (docs/design.md §5), piecewise-linear inverse maps. */
#include "layers/internal.h"
#include <math.h>
#include <string.h>

/* Bins of u per cell: fine enough that a layer of a 1000-layer design spans several. */
#define BINS 2048

/* Accumulate, per bin of u over [0, 1], the measured volume (V) and the integral of |∇u|
 * over it (G): by the coarea formula V_b / G_b is the mean of 1/|∇u| over the level
 * sets of the bin, weighted by their area, i.e. how far (mean distance) one unit of u
 * carries a layer there. */
static void accumulate(const svam_tetmesh *m, const double *u, size_t t, double weight,
                       double *V, double *G)
{
    double f[4], lo = HUGE_VAL, hi = -HUGE_VAL, gn = svam__layers_gradient_norm(m, u, t), below;
    int k, b, b0, b1;
    for (k = 0; k < 4; k++) {
        f[k] = u[m->T[4 * t + k]];
        lo = f[k] < lo ? f[k] : lo;
        hi = f[k] > hi ? f[k] : hi;
    }
    if (!(gn > 0))
        return;
    b0 = (int)floor(lo * BINS), b1 = (int)floor(hi * BINS);
    b0 = b0 < 0 ? 0 : b0 > BINS - 1 ? BINS - 1 : b0;
    b1 = b1 < 0 ? 0 : b1 > BINS - 1 ? BINS - 1 : b1;
    below = 0;
    for (b = b0; b <= b1; b++) {
        double upper = b == b1 ? 1.0 : svam_layers_fraction_below(f, (double)(b + 1) / BINS);
        double part = weight * (upper - below);
        V[b] += part;
        G[b] += part * gn;
        below = upper;
    }
}

/* Levels l_1 < ... < l_{N−1} in (0, 1) of one cell from its bins: with D(s) the mean
 * distance from the component to level s, D(l_k) = k·T where T = D(1)/(N − 1/2): every
 * layer has the mean thickness T, and the last one T/2, since it meets the last layer
 * of the neighbouring cell across the wall (u = 1 on both sides: one layer of one
 * material). Bins without data take the nearest bin's rate. 0 when the cell has none. */
static int cell_levels(const double *V, const double *G, int n, double *lev, double *D)
{
    double rate = 0, T;
    int b, k, first = -1;
    for (b = 0; b < BINS; b++)
        if (G[b] > 0) {
            first = b;
            break;
        }
    if (first < 0)
        return 0;
    rate = V[first] / G[first];
    D[0] = 0;
    for (b = 0; b < BINS; b++) {
        if (G[b] > 0)
            rate = V[b] / G[b];
        D[b + 1] = D[b] + rate / BINS;
    }
    if (!(D[BINS] > 0))
        return 0;
    T = D[BINS] / (n - 0.5);
    for (k = 1, b = 0; k < n; k++) {
        double target = k * T, frac;
        while (b < BINS - 1 && D[b + 1] < target)
            b++;
        frac = D[b + 1] > D[b] ? (target - D[b]) / (D[b + 1] - D[b]) : 0.5;
        frac = frac < 0 ? 0 : frac > 1 ? 1 : frac;
        lev[k] = (b + frac) / BINS;
        if (!(lev[k] > lev[k - 1]))
            return 0; /* bins too coarse for so many layers: keep the field rule */
    }
    return lev[n - 1] < 1.0;
}

/* φ(s) with φ(lev[k]) = k/n for k = 0..n−1 (lev[0] = 0) and φ(1) = 1, linear between. */
static double remap(const double *lev, int n, double s)
{
    int lo = 0, hi = n, k;
    if (s <= 0)
        return s;
    if (s >= 1)
        return s;
    while (hi - lo > 1) { /* the last knot lev[k] <= s */
        int mid = (lo + hi) / 2;
        if (lev[mid] <= s)
            lo = mid;
        else
            hi = mid;
    }
    k = lo;
    {
        double a = lev[k], b = k + 1 < n ? lev[k + 1] : 1.0;
        return ((double)k + (s - a) / (b - a)) / n;
    }
}

svam_status svam_layers_equalize(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                 const int32_t *cell, const double *weight, int layers,
                                 double *u_out, size_t *cells_equalized)
{
    int32_t ncell = 0, c;
    double *V = NULL, *G = NULL, *lev = NULL, *D = NULL;
    int32_t *vcell = NULL;
    uint8_t *ok = NULL;
    size_t t, v;
    svam_status st;
    if (cells_equalized)
        *cells_equalized = 0;
    if (!cell || !weight || !u_out)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "equalize: NULL cells, weights or output");
    if (layers < 1 || layers > (1 << 20))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "equalize: %d layers, must be 1..%d", layers,
                          1 << 20);
    if ((st = svam__layers_check_input(ctx, m, u)))
        return st;
    for (t = 0; t < m->nt; t++)
        ncell = cell[t] + 1 > ncell ? cell[t] + 1 : ncell;
    V = (double *)svam__calloc(ctx, (size_t)ncell * BINS + 1, sizeof *V);
    G = (double *)svam__calloc(ctx, (size_t)ncell * BINS + 1, sizeof *G);
    lev = (double *)svam__malloc_array(ctx, (size_t)ncell * layers + 1, sizeof *lev);
    D = (double *)svam__malloc_array(ctx, BINS + 1, sizeof *D);
    ok = (uint8_t *)svam__calloc(ctx, (size_t)ncell + 1, 1);
    vcell = (int32_t *)svam__malloc_array(ctx, m->nv ? m->nv : 1, sizeof *vcell);
    if (!V || !G || !lev || !D || !ok || !vcell) {
        st = svam__nomem(ctx, "equal layers");
        goto done;
    }
    for (t = 0; t < m->nt; t++)
        if (cell[t] >= 0 && weight[t] > 0)
            accumulate(m, u, t, weight[t], V + (size_t)cell[t] * BINS, G + (size_t)cell[t] * BINS);
    for (c = 0; c < ncell; c++) {
        double *l = lev + (size_t)c * layers;
        l[0] = 0;
        ok[c] = (uint8_t)cell_levels(V + (size_t)c * BINS, G + (size_t)c * BINS, layers, l, D);
        if (cells_equalized)
            *cells_equalized += ok[c];
    }
    for (v = 0; v < m->nv; v++)
        vcell[v] = -1;
    for (t = 0; t < m->nt; t++) {
        int k;
        for (k = 0; k < 4; k++)
            if (vcell[m->T[4 * t + k]] < 0)
                vcell[m->T[4 * t + k]] = cell[t];
    }
    /* a vertex on a wall has u = 1 and one on a component u = 0: both keep their value
       whatever cell they are read from, so the remapped field stays continuous */
    for (v = 0; v < m->nv; v++) {
        c = vcell[v];
        u_out[v] = c >= 0 && ok[c] ? remap(lev + (size_t)c * layers, layers, u[v]) : u[v];
    }
    st = SVAM_OK;
done:
    svam__free(ctx, V);
    svam__free(ctx, G);
    svam__free(ctx, lev);
    svam__free(ctx, D);
    svam__free(ctx, ok);
    svam__free(ctx, vcell);
    return st;
}
