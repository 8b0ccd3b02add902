/* tests/geom/mesh_gen.c — hand-built test meshes (see mesh_gen.h). */
#include "mesh_gen.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

void gen_init(gen_mesh *g) { memset(g, 0, sizeof *g); }

void gen_free(gen_mesh *g)
{
    free(g->m.V);
    free(g->m.T);
    memset(g, 0, sizeof *g);
}

static void *grow(void *p, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap)
        return p;
    while (*cap < need)
        *cap = *cap ? 2 * *cap : 64;
    p = realloc(p, *cap * elem);
    if (!p)
        abort(); /* test data only */
    return p;
}

uint32_t gen_vertex(gen_mesh *g, double x, double y, double z)
{
    double *v;
    g->m.V = (double *)grow(g->m.V, &g->vcap, g->m.nv + 1, 3 * sizeof(double));
    v = g->m.V + 3 * g->m.nv;
    v[0] = x, v[1] = y, v[2] = z;
    return (uint32_t)g->m.nv++;
}

void gen_triangle(gen_mesh *g, uint32_t a, uint32_t b, uint32_t c)
{
    uint32_t *t;
    g->m.T = (uint32_t *)grow(g->m.T, &g->tcap, g->m.nt + 1, 3 * sizeof(uint32_t));
    t = g->m.T + 3 * g->m.nt++;
    t[0] = a, t[1] = b, t[2] = c;
}

/* outward cube faces over corner ids x + 2y + 4z */
static const uint32_t CUBE[12][3] = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6},
                                     {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},
                                     {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};

static void corner(int i, double ox, double oy, double oz, double s, double *p)
{
    p[0] = ox + s * (i & 1);
    p[1] = oy + s * ((i >> 1) & 1);
    p[2] = oz + s * ((i >> 2) & 1);
}

size_t gen_cube(gen_mesh *g, double ox, double oy, double oz, double s, int inward)
{
    uint32_t base = (uint32_t)g->m.nv;
    size_t first = g->m.nt;
    int i;
    for (i = 0; i < 8; i++) {
        double p[3];
        corner(i, ox, oy, oz, s, p);
        gen_vertex(g, p[0], p[1], p[2]);
    }
    for (i = 0; i < 12; i++) {
        if (inward)
            gen_triangle(g, base + CUBE[i][0], base + CUBE[i][2], base + CUBE[i][1]);
        else
            gen_triangle(g, base + CUBE[i][0], base + CUBE[i][1], base + CUBE[i][2]);
    }
    return first;
}

size_t gen_cube_soup(gen_mesh *g, double ox, double oy, double oz, double s)
{
    size_t first = g->m.nt;
    int i, k;
    for (i = 0; i < 12; i++) {
        uint32_t id[3];
        for (k = 0; k < 3; k++) {
            double p[3];
            corner((int)CUBE[i][k], ox, oy, oz, s, p);
            id[k] = gen_vertex(g, p[0], p[1], p[2]);
        }
        gen_triangle(g, id[0], id[1], id[2]);
    }
    return first;
}

void gen_sphere(gen_mesh *g, const double c[3], double r, int nlat, int nlon)
{
    const double pi = 3.14159265358979323846;
    uint32_t north = gen_vertex(g, c[0], c[1], c[2] + r), base, south;
    int i, j;
    base = (uint32_t)g->m.nv;
    for (i = 1; i < nlat; i++) {
        double th = pi * i / nlat;
        for (j = 0; j < nlon; j++) {
            double ph = 2.0 * pi * j / nlon;
            gen_vertex(g, c[0] + r * sin(th) * cos(ph), c[1] + r * sin(th) * sin(ph),
                       c[2] + r * cos(th));
        }
    }
    south = gen_vertex(g, c[0], c[1], c[2] - r);
#define RING(i, j) (base + (uint32_t)(((i) - 1) * nlon + ((j) % nlon)))
    for (j = 0; j < nlon; j++)
        gen_triangle(g, north, RING(1, j), RING(1, j + 1));
    for (i = 1; i + 1 < nlat; i++)
        for (j = 0; j < nlon; j++) {
            gen_triangle(g, RING(i, j), RING(i + 1, j), RING(i + 1, j + 1));
            gen_triangle(g, RING(i, j), RING(i + 1, j + 1), RING(i, j + 1));
        }
    for (j = 0; j < nlon; j++)
        gen_triangle(g, RING(nlat - 1, j), south, RING(nlat - 1, j + 1));
#undef RING
}

void gen_grid_box(gen_mesh *g, const double size[3], int n)
{
    size_t side = (size_t)n + 1, i;
    uint32_t *id = (uint32_t *)malloc(side * side * side * sizeof *id);
    int ax, s, a, b;
    if (!id)
        abort();
    for (i = 0; i < side * side * side; i++)
        id[i] = UINT32_MAX;
    for (ax = 0; ax < 3; ax++)
        for (s = 0; s < 2; s++)
            for (a = 0; a < n; a++)
                for (b = 0; b < n; b++) {
                    uint32_t q[4];
                    int c;
                    for (c = 0; c < 4; c++) {
                        int l[3];
                        size_t k;
                        l[ax] = s * n;
                        l[(ax + 1) % 3] = a + (c == 1 || c == 2);
                        l[(ax + 2) % 3] = b + (c >= 2);
                        k = (size_t)l[0] + side * ((size_t)l[1] + side * (size_t)l[2]);
                        if (id[k] == UINT32_MAX)
                            id[k] = gen_vertex(g, size[0] * l[0] / n, size[1] * l[1] / n,
                                               size[2] * l[2] / n);
                        q[c] = id[k];
                    }
                    if (s) {
                        gen_triangle(g, q[0], q[1], q[2]);
                        gen_triangle(g, q[0], q[2], q[3]);
                    } else {
                        gen_triangle(g, q[0], q[2], q[1]);
                        gen_triangle(g, q[0], q[3], q[2]);
                    }
                }
    free(id);
}
