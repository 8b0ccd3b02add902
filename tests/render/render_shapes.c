/* tests/render/render_shapes.c — welded, outward test meshes with known sections.
 * Based on: latitude-longitude and torus parametrisations (quads split in two). */
#include "render_shapes.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

svam_mesh alloc_mesh(size_t nv, size_t nt)
{
    svam_mesh m;
    m.nv = nv;
    m.nt = nt;
    m.V = (double *)calloc(3 * nv, sizeof(double));
    m.T = (uint32_t *)calloc(3 * nt, sizeof(uint32_t));
    return m;
}

void free_mesh(svam_mesh *m)
{
    free(m->V);
    free(m->T);
    memset(m, 0, sizeof *m);
}

static void set_tri(svam_mesh *m, size_t t, uint32_t a, uint32_t b, uint32_t c)
{
    m->T[3 * t] = a;
    m->T[3 * t + 1] = b;
    m->T[3 * t + 2] = c;
}

svam_mesh box(double x0, double y0, double z0, double x1, double y1, double z1)
{
    static const uint32_t F[12][3] = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5},
                                      {0, 4, 5}, {0, 5, 1}, {2, 3, 7}, {2, 7, 6},
                                      {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
    svam_mesh m = alloc_mesh(8, 12);
    int i;
    for (i = 0; i < 8; i++) {
        m.V[3 * i] = (i & 4) ? x1 : x0;
        m.V[3 * i + 1] = (i & 2) ? y1 : y0;
        m.V[3 * i + 2] = (i & 1) ? z1 : z0;
    }
    for (i = 0; i < 12; i++)
        set_tri(&m, (size_t)i, F[i][0], F[i][1], F[i][2]);
    return m;
}

/* Octahedron |x|+|y|+|z| = 1. */
svam_mesh octahedron(void)
{
    static const double P[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                   {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    static const uint32_t F[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                     {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    svam_mesh m = alloc_mesh(6, 8);
    int i;
    memcpy(m.V, P, sizeof P);
    for (i = 0; i < 8; i++)
        set_tri(&m, (size_t)i, F[i][0], F[i][1], F[i][2]);
    return m;
}

/* Latitude-longitude sphere: nlon around, nlat bands (even: a ring on the equator). */
svam_mesh sphere(double cx, double cy, double cz, double r, int nlon, int nlat)
{
    size_t nv = 2 + (size_t)nlon * (nlat - 1), nt = 2 * (size_t)nlon * (nlat - 1), t = 0;
    svam_mesh m = alloc_mesh(nv, nt);
    int i, j;
    m.V[0] = cx;
    m.V[1] = cy;
    m.V[2] = cz - r;
    m.V[3] = cx;
    m.V[4] = cy;
    m.V[5] = cz + r;
    for (j = 1; j < nlat; j++)
        for (i = 0; i < nlon; i++) {
            double th = PI * j / nlat - PI / 2, ph = 2 * PI * i / nlon;
            double *p = m.V + 3 * (2 + (size_t)(j - 1) * nlon + i);
            p[0] = cx + r * cos(th) * cos(ph);
            p[1] = cy + r * cos(th) * sin(ph);
            p[2] = j * 2 == nlat ? cz : cz + r * sin(th);
        }
#define RING(j, i) ((uint32_t)(2 + (size_t)((j) - 1) * nlon + ((i) % nlon)))
    for (i = 0; i < nlon; i++) {
        set_tri(&m, t++, 0, RING(1, i + 1), RING(1, i));
        set_tri(&m, t++, 1, RING(nlat - 1, i), RING(nlat - 1, i + 1));
        for (j = 1; j + 1 < nlat; j++) {
            set_tri(&m, t++, RING(j, i), RING(j, i + 1), RING(j + 1, i + 1));
            set_tri(&m, t++, RING(j, i), RING(j + 1, i + 1), RING(j + 1, i));
        }
    }
#undef RING
    return m;
}

/* Torus around z: major radius R, tube radius r, n × k quads. */
svam_mesh torus(double R, double r, int n, int k)
{
    svam_mesh m = alloc_mesh((size_t)n * k, 2 * (size_t)n * k);
    int i, j;
    size_t t = 0;
    for (i = 0; i < n; i++)
        for (j = 0; j < k; j++) {
            double a = 2 * PI * i / n, b = 2 * PI * j / k + 0.1;
            double *p = m.V + 3 * ((size_t)i * k + j);
            p[0] = (R + r * cos(b)) * cos(a);
            p[1] = (R + r * cos(b)) * sin(a);
            p[2] = r * sin(b);
        }
#define TV(i, j) ((uint32_t)(((i) % n) * k + ((j) % k)))
    for (i = 0; i < n; i++)
        for (j = 0; j < k; j++) {
            set_tri(&m, t++, TV(i, j), TV(i + 1, j), TV(i + 1, j + 1));
            set_tri(&m, t++, TV(i, j), TV(i + 1, j + 1), TV(i, j + 1));
        }
#undef TV
    return m;
}

