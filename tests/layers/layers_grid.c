/* tests/layers/layers_grid.c — Kuhn (6 tets per cube) grids of the unit cube, jittered.
 * Based on: Kuhn's triangulation of the cube (the 6 monotone paths from corner 000 to 111). */
#include "layers_grid.h"
#include <stdlib.h>
#include <string.h>

double grid_rnd(grid_rng *r)
{
    r->state = r->state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(r->state >> 11) / 9007199254740992.0;
}

double grid_orient(const double *a, const double *b, const double *c, const double *d)
{
    double x[3], y[3], z[3];
    int k;
    for (k = 0; k < 3; k++) {
        x[k] = b[k] - a[k];
        y[k] = c[k] - a[k];
        z[k] = d[k] - a[k];
    }
    return x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0]) +
           x[2] * (y[0] * z[1] - y[1] * z[0]);
}

static void grid_vertices(svam_tetmesh *m, int n, double jitter, grid_rng *rng)
{
    int i, j, k, a;
    for (k = 0; k <= n; k++)
        for (j = 0; j <= n; j++)
            for (i = 0; i <= n; i++) {
                size_t v = ((size_t)k * (n + 1) + j) * (n + 1) + i;
                int idx[3] = {i, j, k};
                int inner = i > 0 && i < n && j > 0 && j < n && k > 0 && k < n;
                for (a = 0; a < 3; a++) {
                    double x = (double)idx[a] / n;
                    if (jitter > 0 && inner)
                        x += jitter * (2 * grid_rnd(rng) - 1) / n;
                    m->V[3 * v + (size_t)a] = x;
                }
            }
}

int grid_mesh(svam_tetmesh *m, int n, double jitter, grid_rng *rng)
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                   {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int i, j, k, s, q;
    size_t t = 0;
    memset(m, 0, sizeof *m);
    m->nv = (size_t)(n + 1) * (n + 1) * (n + 1);
    m->nt = 6 * (size_t)n * n * n;
    m->V = (double *)malloc(3 * m->nv * sizeof(double));
    m->T = (uint32_t *)malloc(4 * m->nt * sizeof(uint32_t));
    if (!m->V || !m->T) {
        grid_free(m);
        return 1;
    }
    grid_vertices(m, n, jitter, rng);
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)
                for (s = 0; s < 6; s++) {
                    int c[3] = {i, j, k};
                    uint32_t *T = m->T + 4 * t++;
                    for (q = 0; q < 4; q++) {
                        if (q > 0)
                            c[perm[s][q - 1]]++;
                        T[q] = (uint32_t)(((size_t)c[2] * (n + 1) + c[1]) * (n + 1) + c[0]);
                    }
                    if (grid_orient(m->V + 3 * T[0], m->V + 3 * T[1], m->V + 3 * T[2],
                                    m->V + 3 * T[3]) < 0) {
                        uint32_t x = T[2];
                        T[2] = T[3];
                        T[3] = x;
                    }
                }
    return 0;
}

void grid_free(svam_tetmesh *m)
{
    free(m->V);
    free(m->T);
    memset(m, 0, sizeof *m);
}
