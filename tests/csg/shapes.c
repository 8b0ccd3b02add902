/* tests/csg/shapes.c — test solids for the Boolean tests and benchmarks. */
#include "shapes.h"
#include "core/internal.h"
#include <math.h>

static svam_status alloc_mesh(svam_ctx *ctx, svam_mesh *m, size_t nv, size_t nt)
{
    m->nv = nv;
    m->nt = nt;
    m->V = (double *)svam__malloc_array(ctx, 3 * nv, sizeof(double));
    m->T = (uint32_t *)svam__malloc_array(ctx, 3 * nt, sizeof(uint32_t));
    if (!m->V || !m->T) {
        svam_mesh_free(ctx, m);
        return SVAM_E_NOMEM;
    }
    return SVAM_OK;
}

svam_status shape_box(svam_ctx *ctx, const double lo[3], const double hi[3], svam_mesh *m)
{
    static const uint32_t F[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                   2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 0, 4, 7, 0, 7, 3};
    int i;
    svam_status st = alloc_mesh(ctx, m, 8, 12);
    if (st)
        return st;
    for (i = 0; i < 8; i++) {
        m->V[3 * i + 0] = (i == 1 || i == 2 || i == 5 || i == 6) ? hi[0] : lo[0];
        m->V[3 * i + 1] = (i == 2 || i == 3 || i == 6 || i == 7) ? hi[1] : lo[1];
        m->V[3 * i + 2] = i >= 4 ? hi[2] : lo[2];
    }
    memcpy(m->T, F, sizeof F);
    return SVAM_OK;
}

svam_status shape_tet(svam_ctx *ctx, const double c[3], double r, svam_mesh *m)
{
    static const double P[12] = {1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1};
    static const uint32_t F[12] = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
    int i, k;
    svam_status st = alloc_mesh(ctx, m, 4, 4);
    if (st)
        return st;
    for (i = 0; i < 4; i++)
        for (k = 0; k < 3; k++)
            m->V[3 * i + k] = c[k] + r * P[3 * i + k] / sqrt(3.0);
    memcpy(m->T, F, sizeof F);
    return SVAM_OK;
}

svam_status shape_sphere(svam_ctx *ctx, const double c[3], double r, int nu, int nv, svam_mesh *m)
{
    size_t nvert = (size_t)nu * (nv - 1) + 2, t = 0;
    int i, j;
    const double pi = 3.14159265358979323846;
    svam_status st = alloc_mesh(ctx, m, nvert, 2 * (size_t)nu * (nv - 1));
    if (st)
        return st;
    m->V[0] = c[0];
    m->V[1] = c[1];
    m->V[2] = c[2] - r;
    m->V[3 * (nvert - 1) + 0] = c[0];
    m->V[3 * (nvert - 1) + 1] = c[1];
    m->V[3 * (nvert - 1) + 2] = c[2] + r;
    for (j = 1; j < nv; j++)
        for (i = 0; i < nu; i++) {
            double th = pi * j / nv, ph = 2 * pi * i / nu;
            size_t v = 1 + (size_t)(j - 1) * nu + i;
            m->V[3 * v + 0] = c[0] + r * sin(th) * cos(ph);
            m->V[3 * v + 1] = c[1] + r * sin(th) * sin(ph);
            m->V[3 * v + 2] = c[2] - r * cos(th);
        }
    for (i = 0; i < nu; i++) {
        uint32_t a = 1 + i, b = 1 + (i + 1) % nu;
        m->T[t++] = 0;
        m->T[t++] = b;
        m->T[t++] = a;
    }
    for (j = 1; j + 1 < nv; j++)
        for (i = 0; i < nu; i++) {
            uint32_t a = 1 + (j - 1) * nu + i, b = 1 + (j - 1) * nu + (i + 1) % nu;
            uint32_t c2 = a + nu, d = b + nu;
            m->T[t++] = a;
            m->T[t++] = b;
            m->T[t++] = d;
            m->T[t++] = a;
            m->T[t++] = d;
            m->T[t++] = c2;
        }
    for (i = 0; i < nu; i++) {
        uint32_t a = 1 + (nv - 2) * nu + i, b = 1 + (nv - 2) * nu + (i + 1) % nu;
        m->T[t++] = (uint32_t)(nvert - 1);
        m->T[t++] = a;
        m->T[t++] = b;
    }
    return SVAM_OK;
}

svam_status shape_append(svam_ctx *ctx, svam_mesh *a, const svam_mesh *b, int flip)
{
    double *V = (double *)svam__realloc_array(ctx, a->V, 3 * (a->nv + b->nv), sizeof(double));
    uint32_t *T;
    size_t i;
    if (!V)
        return SVAM_E_NOMEM;
    a->V = V;
    T = (uint32_t *)svam__realloc_array(ctx, a->T, 3 * (a->nt + b->nt), sizeof(uint32_t));
    if (!T)
        return SVAM_E_NOMEM;
    a->T = T;
    memcpy(a->V + 3 * a->nv, b->V, 3 * b->nv * sizeof(double));
    for (i = 0; i < b->nt; i++) {
        a->T[3 * (a->nt + i) + 0] = b->T[3 * i + 0] + (uint32_t)a->nv;
        a->T[3 * (a->nt + i) + 1] = b->T[3 * i + (flip ? 2 : 1)] + (uint32_t)a->nv;
        a->T[3 * (a->nt + i) + 2] = b->T[3 * i + (flip ? 1 : 2)] + (uint32_t)a->nv;
    }
    a->nv += b->nv;
    a->nt += b->nt;
    return SVAM_OK;
}

/* Menger sponge as the boundary of a union of unit cubes on a 3^k grid: emit each face
 * between a filled and an empty cell (two triangles), vertices on the integer lattice. */
static int filled(int x, int y, int z, int level)
{
    int l;
    for (l = 0; l < level; l++) {
        int c = (x % 3 == 1) + (y % 3 == 1) + (z % 3 == 1);
        if (c >= 2)
            return 0;
        x /= 3;
        y /= 3;
        z /= 3;
    }
    return 1;
}

svam_status shape_menger(svam_ctx *ctx, int level, double s, svam_mesh *m)
{
    int n = 1, x, y, z, pass;
    size_t nf = 0, f;
    svam_status st;
    for (x = 0; x < level; x++)
        n *= 3;
    for (pass = 0; pass < 2; pass++) {
        f = 0;
        for (x = 0; x < n; x++)
            for (y = 0; y < n; y++)
                for (z = 0; z < n; z++) {
                    int ax, dir;
                    if (!filled(x, y, z, level))
                        continue;
                    for (ax = 0; ax < 3; ax++)
                        for (dir = -1; dir <= 1; dir += 2) {
                            int c[3], nb[3], k, ok;
                            c[0] = x;
                            c[1] = y;
                            c[2] = z;
                            for (k = 0; k < 3; k++)
                                nb[k] = c[k];
                            nb[ax] += dir;
                            ok = nb[ax] < 0 || nb[ax] >= n || !filled(nb[0], nb[1], nb[2], level);
                            if (!ok)
                                continue;
                            if (pass == 1) {
                                /* face quad at c[ax] + (dir > 0) on axis ax */
                                int u = (ax + 1) % 3, v = (ax + 2) % 3, q;
                                double P[4][3];
                                for (q = 0; q < 4; q++) {
                                    P[q][ax] = c[ax] + (dir > 0);
                                    P[q][u] = c[u] + (q == 1 || q == 2);
                                    P[q][v] = c[v] + (q >= 2);
                                }
                                for (q = 0; q < 4; q++)
                                    for (k = 0; k < 3; k++)
                                        m->V[3 * (4 * f + q) + k] = P[q][k] * s / n;
                                if (dir > 0) {
                                    uint32_t T6[6] = {0, 1, 2, 0, 2, 3};
                                    for (k = 0; k < 6; k++)
                                        m->T[6 * f + k] = (uint32_t)(4 * f) + T6[k];
                                } else {
                                    uint32_t T6[6] = {0, 2, 1, 0, 3, 2};
                                    for (k = 0; k < 6; k++)
                                        m->T[6 * f + k] = (uint32_t)(4 * f) + T6[k];
                                }
                            }
                            f++;
                        }
                }
        if (pass == 0) {
            nf = f;
            st = alloc_mesh(ctx, m, 4 * nf, 2 * nf);
            if (st)
                return st;
        }
    }
    return SVAM_OK;
}

void shape_transform(svam_mesh *m, const double R[9], const double t[3])
{
    size_t i;
    for (i = 0; i < m->nv; i++) {
        double *p = m->V + 3 * i, q[3];
        int k;
        for (k = 0; k < 3; k++)
            q[k] = R[3 * k] * p[0] + R[3 * k + 1] * p[1] + R[3 * k + 2] * p[2] + t[k];
        memcpy(p, q, sizeof q);
    }
}

double shape_rand(unsigned long long *s)
{
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return (double)(*s >> 11) / 9007199254740992.0;
}

void shape_random_rotation(unsigned long long *s, double R[9])
{
    /* from a random unit quaternion (Shoemake) */
    double u1 = shape_rand(s), u2 = shape_rand(s), u3 = shape_rand(s);
    const double pi = 3.14159265358979323846;
    double a = sqrt(1 - u1) * sin(2 * pi * u2), b = sqrt(1 - u1) * cos(2 * pi * u2);
    double c = sqrt(u1) * sin(2 * pi * u3), d = sqrt(u1) * cos(2 * pi * u3);
    R[0] = 1 - 2 * (c * c + d * d);
    R[1] = 2 * (b * c - a * d);
    R[2] = 2 * (b * d + a * c);
    R[3] = 2 * (b * c + a * d);
    R[4] = 1 - 2 * (b * b + d * d);
    R[5] = 2 * (c * d - a * b);
    R[6] = 2 * (b * d - a * c);
    R[7] = 2 * (c * d + a * b);
    R[8] = 1 - 2 * (b * b + c * c);
}
