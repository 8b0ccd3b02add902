/* svam/shapes.c — closed, outward triangle meshes of simple solids (boxes, cylinders,
 * spheres), placed by a rotation and a translation: the parts of the demo circuit and a
 * convenience for callers who build scenes in code. */
#include "svam/svam.h"
#include "core/internal.h"
#include <math.h>

#define SVAM_PI 3.14159265358979323846

static svam_status alloc_mesh(svam_ctx *ctx, size_t nv, size_t nt, svam_mesh *out)
{
    out->V = (double *)svam__malloc_array(ctx, nv * 3, sizeof(double));
    out->T = (uint32_t *)svam__malloc_array(ctx, nt * 3, sizeof(uint32_t));
    if (!out->V || !out->T) {
        svam_mesh_free(ctx, out);
        return svam__nomem(ctx, "shape mesh");
    }
    out->nv = nv;
    out->nt = nt;
    return SVAM_OK;
}

/* Rotation about z by rz, then y by ry, then x by rx (degrees), then translation. */
static void place(svam_mesh *m, const svam_placement *p)
{
    double cx, sx, cy, sy, cz, sz;
    size_t i;
    if (!p)
        return;
    cx = cos(p->rotate_deg[0] * SVAM_PI / 180.0);
    sx = sin(p->rotate_deg[0] * SVAM_PI / 180.0);
    cy = cos(p->rotate_deg[1] * SVAM_PI / 180.0);
    sy = sin(p->rotate_deg[1] * SVAM_PI / 180.0);
    cz = cos(p->rotate_deg[2] * SVAM_PI / 180.0);
    sz = sin(p->rotate_deg[2] * SVAM_PI / 180.0);
    for (i = 0; i < m->nv; i++) {
        double *v = m->V + 3 * i;
        double x = v[0], y = v[1], z = v[2], t;
        t = cz * x - sz * y; y = sz * x + cz * y; x = t;       /* about z */
        t = cy * x + sy * z; z = -sy * x + cy * z; x = t;      /* about y */
        t = cx * y - sx * z; z = sx * y + cx * z; y = t;       /* about x */
        v[0] = x + p->translate[0];
        v[1] = y + p->translate[1];
        v[2] = z + p->translate[2];
    }
}

svam_status svam_shape_box(svam_ctx *ctx, const double size[3], const svam_placement *p,
                           svam_mesh *out)
{
    /* Corner i has coordinate bits (x = i&1, y = i&2, z = i&4). Faces CCW from outside. */
    static const uint32_t faces[12][3] = {
        {0, 2, 3}, {0, 3, 1}, /* z- */ {4, 5, 7}, {4, 7, 6}, /* z+ */
        {0, 1, 5}, {0, 5, 4}, /* y- */ {2, 6, 7}, {2, 7, 3}, /* y+ */
        {0, 4, 6}, {0, 6, 2}, /* x- */ {1, 3, 7}, {1, 7, 5}, /* x+ */
    };
    svam_status st;
    int i, k;
    svam_mesh m = {0};
    if (!(size[0] > 0 && size[1] > 0 && size[2] > 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "box size must be positive");
    st = alloc_mesh(ctx, 8, 12, &m);
    if (st)
        return st;
    for (i = 0; i < 8; i++)
        for (k = 0; k < 3; k++)
            m.V[3 * i + k] = ((i >> k) & 1 ? 0.5 : -0.5) * size[k];
    for (i = 0; i < 12; i++)
        for (k = 0; k < 3; k++)
            m.T[3 * i + k] = faces[i][k];
    place(&m, p);
    *out = m;
    return SVAM_OK;
}

svam_status svam_shape_cylinder(svam_ctx *ctx, double radius, double height, int segments,
                                const svam_placement *p, svam_mesh *out)
{
    svam_status st;
    svam_mesh m = {0};
    uint32_t n, i, t = 0;
    if (!(radius > 0 && height > 0) || segments < 3 || segments > 1 << 20)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "cylinder needs radius > 0, height > 0 and 3..2^20 segments");
    n = (uint32_t)segments;
    /* vertices: n bottom ring, n top ring, bottom centre, top centre */
    st = alloc_mesh(ctx, 2 * (size_t)n + 2, 4 * (size_t)n, &m);
    if (st)
        return st;
    for (i = 0; i < n; i++) {
        double a = 2.0 * SVAM_PI * i / n;
        double x = radius * cos(a), y = radius * sin(a);
        m.V[3 * i] = x, m.V[3 * i + 1] = y, m.V[3 * i + 2] = -0.5 * height;
        m.V[3 * (n + i)] = x, m.V[3 * (n + i) + 1] = y, m.V[3 * (n + i) + 2] = 0.5 * height;
    }
    m.V[3 * 2 * n] = 0, m.V[3 * 2 * n + 1] = 0, m.V[3 * 2 * n + 2] = -0.5 * height;
    m.V[3 * (2 * n + 1)] = 0, m.V[3 * (2 * n + 1) + 1] = 0, m.V[3 * (2 * n + 1) + 2] = 0.5 * height;
    for (i = 0; i < n; i++) {
        uint32_t j = (i + 1) % n;
        uint32_t *T = m.T;
        T[t++] = i, T[t++] = j, T[t++] = n + j;                 /* side */
        T[t++] = i, T[t++] = n + j, T[t++] = n + i;
        T[t++] = 2 * n, T[t++] = j, T[t++] = i;                 /* bottom, seen from below */
        T[t++] = 2 * n + 1, T[t++] = n + i, T[t++] = n + j;     /* top */
    }
    place(&m, p);
    *out = m;
    return SVAM_OK;
}

svam_status svam_shape_sphere(svam_ctx *ctx, double radius, int rings, int segments,
                              const svam_placement *p, svam_mesh *out)
{
    svam_status st;
    svam_mesh m = {0};
    uint32_t r, s, nr, ns, t = 0;
    if (!(radius > 0) || rings < 2 || segments < 3 || rings > 1 << 14 || segments > 1 << 14)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "sphere needs radius > 0, 2..16384 rings and 3..16384 segments");
    nr = (uint32_t)rings;
    ns = (uint32_t)segments;
    /* poles 0 (south) and 1 (north), then (nr-1) rings of ns vertices */
    st = alloc_mesh(ctx, 2 + (size_t)(nr - 1) * ns, 2 * (size_t)ns * (nr - 1), &m);
    if (st)
        return st;
    m.V[0] = 0, m.V[1] = 0, m.V[2] = -radius;
    m.V[3] = 0, m.V[4] = 0, m.V[5] = radius;
    for (r = 1; r < nr; r++) {
        double phi = SVAM_PI * r / nr - 0.5 * SVAM_PI;
        for (s = 0; s < ns; s++) {
            double th = 2.0 * SVAM_PI * s / ns;
            double *v = m.V + 3 * (2 + (size_t)(r - 1) * ns + s);
            v[0] = radius * cos(phi) * cos(th);
            v[1] = radius * cos(phi) * sin(th);
            v[2] = radius * sin(phi);
        }
    }
#define RING(r_, s_) (2 + ((r_) - 1) * ns + ((s_) % ns))
    for (s = 0; s < ns; s++) {
        m.T[t++] = 0, m.T[t++] = RING(1, s + 1), m.T[t++] = RING(1, s);
        m.T[t++] = 1, m.T[t++] = RING(nr - 1, s), m.T[t++] = RING(nr - 1, s + 1);
    }
    for (r = 1; r + 1 < nr; r++)
        for (s = 0; s < ns; s++) {
            m.T[t++] = RING(r, s), m.T[t++] = RING(r, s + 1), m.T[t++] = RING(r + 1, s + 1);
            m.T[t++] = RING(r, s), m.T[t++] = RING(r + 1, s + 1), m.T[t++] = RING(r + 1, s);
        }
#undef RING
    place(&m, p);
    *out = m;
    return SVAM_OK;
}
