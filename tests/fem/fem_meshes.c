/* tests/fem/fem_meshes.c — structured tet meshes (Kuhn-split grids, cube-sphere shells).
 * Based on: Kuhn's triangulation of the cube into 6 tets around its main diagonal (it
 * conforms across neighbouring cubes when every cube uses the same axis order). */
#include "fem_meshes.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

static const int kuhn_perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};

static double orient(const double *V, const uint32_t *t)
{
    const double *a = V + 3 * t[0], *b = V + 3 * t[1], *c = V + 3 * t[2], *d = V + 3 * t[3];
    double u[3], v[3], w[3];
    int k;
    for (k = 0; k < 3; k++) {
        u[k] = b[k] - a[k];
        v[k] = c[k] - a[k];
        w[k] = d[k] - a[k];
    }
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
           u[2] * (v[0] * w[1] - v[1] * w[0]);
}

/* corner[bits] with bit0/1/2 = step along local axis 0/1/2; writes 6 tets. */
static void kuhn_cell(const uint32_t corner[8], const double *V, uint32_t *T)
{
    int p;
    for (p = 0; p < 6; p++) {
        int b1 = 1 << kuhn_perm[p][0], b2 = b1 | (1 << kuhn_perm[p][1]);
        uint32_t *t = T + 4 * p;
        t[0] = corner[0];
        t[1] = corner[b1];
        t[2] = corner[b2];
        t[3] = corner[7];
        if (orient(V, t) < 0.0) {
            uint32_t s = t[1];
            t[1] = t[2];
            t[2] = s;
        }
    }
}

static unsigned lcg(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

int fem_grid_mesh(int nx, int ny, int nz, double h, double jitter, unsigned seed,
                  svam_tetmesh *m)
{
    size_t sx = (size_t)nx + 1, sy = (size_t)ny + 1, sz = (size_t)nz + 1;
    size_t i, j, k, c = 0;
    memset(m, 0, sizeof *m);
    m->nv = sx * sy * sz;
    m->nt = 6 * (size_t)nx * ny * nz;
    m->V = (double *)malloc(3 * m->nv * sizeof(double));
    m->T = (uint32_t *)malloc(4 * m->nt * sizeof(uint32_t));
    if (!m->V || !m->T) {
        fem_mesh_free(m);
        return 1;
    }
    for (k = 0; k < sz; k++)
        for (j = 0; j < sy; j++)
            for (i = 0; i < sx; i++) {
                size_t v = i + sx * (j + sy * k);
                size_t ijk[3];
                int a;
                ijk[0] = i;
                ijk[1] = j;
                ijk[2] = k;
                for (a = 0; a < 3; a++) {
                    double r = (double)(lcg(&seed) & 0xFFFF) / 65535.0 * 2.0 - 1.0;
                    int inner = i > 0 && j > 0 && k > 0 && i < sx - 1 && j < sy - 1 && k < sz - 1;
                    m->V[3 * v + a] = h * ((double)ijk[a] + (inner ? jitter * r : 0.0));
                }
            }
    for (k = 0; k < (size_t)nz; k++)
        for (j = 0; j < (size_t)ny; j++)
            for (i = 0; i < (size_t)nx; i++) {
                uint32_t corner[8];
                int b;
                for (b = 0; b < 8; b++)
                    corner[b] = (uint32_t)((i + (b & 1)) + sx * ((j + ((b >> 1) & 1)) + sy * (k + ((b >> 2) & 1))));
                kuhn_cell(corner, m->V, m->T + 4 * c);
                c += 6;
            }
    return 0;
}

/* Equiangular cube-sphere direction of surface lattice point (i,j,k) in [0,n]^3. */
static void cube_sphere_dir(int n, const int ijk[3], double d[3])
{
    double len = 0.0;
    int a;
    for (a = 0; a < 3; a++) {
        d[a] = tan(0.25 * 3.14159265358979323846 * (2.0 * ijk[a] / n - 1.0));
        len += d[a] * d[a];
    }
    len = sqrt(len);
    for (a = 0; a < 3; a++)
        d[a] /= len;
}

int fem_shell_mesh(int n, int nr, double r1, double r2, svam_tetmesh *m, int **layer)
{
    size_t s = (size_t)n + 1, ns = 0, l, c = 0;
    int32_t *sid = (int32_t *)malloc(s * s * s * sizeof(int32_t));
    int i, j, k, ax, side;
    memset(m, 0, sizeof *m);
    if (layer)
        *layer = NULL;
    if (!sid)
        return 1;
    for (i = 0; i <= n; i++)
        for (j = 0; j <= n; j++)
            for (k = 0; k <= n; k++) {
                int onb = i == 0 || j == 0 || k == 0 || i == n || j == n || k == n;
                sid[((size_t)i * s + j) * s + k] = onb ? (int32_t)ns++ : -1;
            }
    m->nv = ns * ((size_t)nr + 1);
    m->nt = 6 * 6 * (size_t)n * n * nr;
    m->V = (double *)malloc(3 * m->nv * sizeof(double));
    m->T = (uint32_t *)malloc(4 * m->nt * sizeof(uint32_t));
    if (layer)
        *layer = (int *)malloc(m->nv * sizeof(int));
    if (!m->V || !m->T || (layer && !*layer)) {
        free(sid);
        fem_mesh_free(m);
        if (layer) {
            free(*layer);
            *layer = NULL;
        }
        return 1;
    }
    for (i = 0; i <= n; i++)
        for (j = 0; j <= n; j++)
            for (k = 0; k <= n; k++) {
                int ijk[3];
                double d[3];
                int32_t id = sid[((size_t)i * s + j) * s + k];
                if (id < 0)
                    continue;
                ijk[0] = i;
                ijk[1] = j;
                ijk[2] = k;
                cube_sphere_dir(n, ijk, d);
                for (l = 0; l <= (size_t)nr; l++) {
                    double r = l == (size_t)nr ? r2 : r1 + (r2 - r1) * (double)l / nr;
                    size_t v = l * ns + (size_t)id;
                    m->V[3 * v] = r * d[0];
                    m->V[3 * v + 1] = r * d[1];
                    m->V[3 * v + 2] = r * d[2];
                    if (layer)
                        (*layer)[v] = (int)l;
                }
            }
    for (ax = 0; ax < 3; ax++)
        for (side = 0; side <= n; side += n)
            for (i = 0; i < n; i++)
                for (j = 0; j < n; j++)
                    for (l = 0; l < (size_t)nr; l++) {
                        /* local axes: the two other global axes in increasing order, then r */
                        int a = ax == 0 ? 1 : 0, b = ax == 2 ? 1 : 2, bits;
                        uint32_t corner[8];
                        for (bits = 0; bits < 8; bits++) {
                            int p[3];
                            p[ax] = side;
                            p[a] = i + (bits & 1);
                            p[b] = j + ((bits >> 1) & 1);
                            corner[bits] = (uint32_t)((l + ((bits >> 2) & 1)) * ns +
                                (size_t)sid[((size_t)p[0] * s + p[1]) * s + p[2]]);
                        }
                        kuhn_cell(corner, m->V, m->T + 4 * c);
                        c += 6;
                    }
    free(sid);
    return 0;
}

void fem_mesh_free(svam_tetmesh *m)
{
    free(m->V);
    free(m->T);
    free(m->region);
    free(m->F);
    free(m->fmarker);
    free(m->N);
    memset(m, 0, sizeof *m);
}

int fem_mesh_shuffle(svam_tetmesh *m, unsigned seed)
{
    uint32_t *perm = (uint32_t *)malloc(m->nv * sizeof(uint32_t));
    double *V = (double *)malloc(3 * m->nv * sizeof(double));
    size_t i;
    if (!perm || !V) {
        free(perm);
        free(V);
        return 1;
    }
    for (i = 0; i < m->nv; i++)
        perm[i] = (uint32_t)i;
    for (i = m->nv; i > 1; i--) {
        size_t r = (((size_t)lcg(&seed) << 24) ^ lcg(&seed)) % i;
        uint32_t t = perm[i - 1];
        perm[i - 1] = perm[r];
        perm[r] = t;
    }
    for (i = 0; i < m->nv; i++)
        memcpy(V + 3 * (size_t)perm[i], m->V + 3 * i, 3 * sizeof(double));
    for (i = 0; i < 4 * m->nt; i++)
        m->T[i] = perm[m->T[i]];
    free(m->V);
    m->V = V;
    free(perm);
    return 0;
}
