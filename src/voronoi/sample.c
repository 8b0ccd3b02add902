/* voronoi/sample.c — surface samples of the components: vertices, points along edges and
 * a barycentric grid inside each triangle, so that no gap exceeds the spacing h.
 * Based on: regular barycentric subdivision of triangles (no paper needed). */
#include "voronoi/internal.h"
#include "geom/internal.h"
#include <math.h>

static double dist3(const double *a, const double *b)
{
    double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return sqrt(x * x + y * y + z * z);
}

static size_t steps(double len, double h)
{
    double m = ceil(len / h);
    if (!(m >= 1))
        return 1;
    if (m > 1e7)
        return 10000000;
    return (size_t)m;
}

/* Number of samples svam__sample_mesh would add for m at spacing h (vertices counted
 * once per vertex, edges once per triangle side, so an upper bound). */
double svam__sample_count(const svam_mesh *m, double h)
{
    double c = (double)m->nv;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *f = m->T + 3 * t;
        const double *a = m->V + 3 * (size_t)f[0], *b = m->V + 3 * (size_t)f[1],
                     *e = m->V + 3 * (size_t)f[2];
        double la = dist3(a, b), lb = dist3(b, e), lc = dist3(e, a);
        double mx = la > lb ? la : lb;
        double k;
        if (lc > mx)
            mx = lc;
        k = (double)steps(mx, h);
        c += (k - 1) * (k - 2) / 2 + ((double)steps(la, h) - 1) + ((double)steps(lb, h) - 1) +
             ((double)steps(lc, h) - 1);
    }
    return c;
}

static svam_status push_pt(svam_ctx *ctx, svam__vec *pts, svam__vec *lab, const double *p,
                           int32_t label)
{
    svam_status st = svam__vec_push(ctx, pts, p, 1);
    if (!st)
        st = svam__vec_push(ctx, lab, &label, 1);
    return st;
}

/* Append the samples of m (label) to pts (elements double[3]) and lab (int32). */
svam_status svam__sample_mesh(svam_ctx *ctx, const svam_mesh *m, double h, int32_t label,
                              svam__vec *pts, svam__vec *lab)
{
    svam_status st = SVAM_OK;
    uint64_t *ek = NULL;
    uint32_t *ev = NULL;
    size_t i, t, ne = 0;
    unsigned char *used = svam__calloc(ctx, m->nv ? m->nv : 1, 1);
    if (!used)
        return svam__nomem(ctx, "samples");
    for (t = 0; t < 3 * m->nt; t++)
        used[m->T[t]] = 1;
    for (i = 0; i < m->nv && !st; i++)
        if (used[i])
            st = push_pt(ctx, pts, lab, m->V + 3 * i, label);
    svam__free(ctx, used);
    if (st)
        return st;
    /* unique edges (smaller index first) so both triangles of an edge share its samples */
    ek = svam__malloc_array(ctx, 3 * m->nt + 1, sizeof *ek);
    ev = svam__malloc_array(ctx, 3 * m->nt + 1, sizeof *ev);
    if (!ek || !ev) {
        st = svam__nomem(ctx, "sample edges");
        goto done;
    }
    for (t = 0; t < m->nt; t++) {
        int k;
        for (k = 0; k < 3; k++) {
            uint64_t a = m->T[3 * t + (size_t)k], b = m->T[3 * t + (size_t)(k + 1) % 3];
            ek[ne] = a < b ? (a << 32 | b) : (b << 32 | a);
            ev[ne] = (uint32_t)ne;
            ne++;
        }
    }
    if ((st = svam__radix_sort_u64(ctx, ek, ev, ne)) != SVAM_OK)
        goto done;
    for (i = 0; i < ne && !st; i++) {
        const double *a, *b;
        size_t k, s;
        if (i > 0 && ek[i] == ek[i - 1])
            continue;
        a = m->V + 3 * (size_t)(ek[i] >> 32);
        b = m->V + 3 * (size_t)(ek[i] & 0xFFFFFFFFu);
        s = steps(dist3(a, b), h);
        for (k = 1; k < s && !st; k++) {
            double p[3], w = (double)k / (double)s;
            int c;
            for (c = 0; c < 3; c++)
                p[c] = a[c] + (b[c] - a[c]) * w;
            st = push_pt(ctx, pts, lab, p, label);
        }
    }
    for (t = 0; t < m->nt && !st; t++) {
        const uint32_t *f = m->T + 3 * t;
        const double *a = m->V + 3 * (size_t)f[0], *b = m->V + 3 * (size_t)f[1],
                     *c = m->V + 3 * (size_t)f[2];
        double mx = dist3(a, b), l;
        size_t s, u, v;
        if ((l = dist3(b, c)) > mx) mx = l;
        if ((l = dist3(c, a)) > mx) mx = l;
        s = steps(mx, h);
        for (u = 1; u + 1 < s && !st; u++)
            for (v = 1; u + v < s && !st; v++) {
                double p[3], wu = (double)u / (double)s, wv = (double)v / (double)s;
                int k;
                for (k = 0; k < 3; k++)
                    p[k] = a[k] + (b[k] - a[k]) * wu + (c[k] - a[k]) * wv;
                st = push_pt(ctx, pts, lab, p, label);
            }
    }
done:
    svam__free(ctx, ek);
    svam__free(ctx, ev);
    return st;
}
