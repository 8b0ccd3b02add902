/* voronoi/sample.c — surface samples of the components: vertices, points along edges and
 * a barycentric grid inside each triangle, so that no gap exceeds the spacing h.
 * Based on: regular barycentric subdivision of triangles (no paper needed). */
#include "voronoi/internal.h"
#include "geom/internal.h"
#include <math.h>
#include <string.h>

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

/* ---- feet: samples mirrored across narrow gaps ---------------------------------------
 * Where two components come closer than a few spacings, a regular sampling would have
 * to be about as fine as the gap for every point of each surface to lie nearer to its
 * own samples than to the other's (cost (area / gap)^2). Instead every sample p of one
 * component within `radius` of another gets its foot q (the closest point of the other
 * component) as a sample of that other component. Across a locally flat gap the two
 * sample sets are then mirror images: a point x of A and a sample b of B with foot a_b
 * on A satisfy |x - b|^2 = |x - a_b|^2 + |b - a_b|^2 > |x - a_b|^2, so x lies in A's
 * cells at any spacing, and the Voronoi facets between the mirrored pairs are the
 * mid-surface of the gap. Curved or tilted places keep the exact check of the cells
 * and its finer retries as the guard. */

typedef struct foot_query {
    const svam__sample_scene *sc;
    const double *p;
    int32_t label; /* the triangles of this component are skipped... */
    int32_t only;  /* ...or, when >= 0, only this component's are visited */
    double best_d2, foot[3];
    int32_t best_label;
} foot_query;

static svam_status foot_hit(void *user, uint32_t g)
{
    foot_query *f = (foot_query *)user;
    const svam__sample_scene *sc = f->sc;
    int32_t c = (int32_t)sc->tri_comp[g];
    const svam_mesh *m;
    const uint32_t *t;
    double q[3], d2 = 0;
    int k;
    if (c == f->label || (f->only >= 0 && c != f->only))
        return SVAM_OK;
    m = &sc->comp[c];
    t = m->T + 3 * (size_t)sc->tri_local[g];
    svam__closest_on_triangle(f->p, m->V + 3 * (size_t)t[0], m->V + 3 * (size_t)t[1],
                              m->V + 3 * (size_t)t[2], q);
    for (k = 0; k < 3; k++)
        d2 += (q[k] - f->p[k]) * (q[k] - f->p[k]);
    if (d2 < f->best_d2 || (d2 == f->best_d2 && c < f->best_label)) {
        f->best_d2 = d2;
        f->best_label = c;
        memcpy(f->foot, q, sizeof f->foot);
    }
    return SVAM_OK;
}

/* Bucket of a point on a grid of step cell, with its label, hashed to 64 bits. */
static uint64_t bucket_key(const double *p, int32_t label, double cell)
{
    uint64_t h = (uint64_t)(uint32_t)label * 0x9E3779B97F4A7C15ull;
    int k;
    for (k = 0; k < 3; k++) {
        int64_t q = (int64_t)floor(p[k] / cell + 0.5);
        h ^= (uint64_t)q + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
        h *= 0xBF58476D1CE4E5B9ull;
    }
    return h ^ (h >> 31);
}

static int same_bucket(const double *p, const double *q, double cell)
{
    int k;
    for (k = 0; k < 3; k++)
        if (floor(p[k] / cell + 0.5) != floor(q[k] / cell + 0.5))
            return 0;
    return 1;
}

/* Drop the feet (samples first..len-1) that fall on an earlier sample of the same
 * component (same bucket of step cell): the two faces of a gap are often sampled on
 * one lattice, so a foot lands on the other side's own sample up to rounding, and the
 * pair, moved apart by the jitter, would make clusters of Voronoi vertices a few
 * 1e-6 apart. Kept samples keep their order. */
static svam_status drop_coincident_feet(svam_ctx *ctx, size_t first, double cell, svam__vec *pts,
                                        svam__vec *lab, svam__vec *gap)
{
    size_t n = pts->len, i, j, out;
    uint64_t *key = svam__malloc_array(ctx, n ? n : 1, sizeof *key);
    uint32_t *idx = svam__malloc_array(ctx, n ? n : 1, sizeof *idx);
    unsigned char *drop = svam__calloc(ctx, n ? n : 1, 1);
    double *P = (double *)pts->data;
    int32_t *L = (int32_t *)lab->data;
    double *G = (double *)gap->data;
    svam_status st = SVAM_OK;
    if (!key || !idx || !drop) {
        st = svam__nomem(ctx, "sample feet");
        goto done;
    }
    for (i = 0; i < n; i++) {
        key[i] = bucket_key(P + 3 * i, L[i], cell);
        idx[i] = (uint32_t)i;
    }
    if ((st = svam__radix_sort_u64(ctx, key, idx, n)) != SVAM_OK)
        goto done;
    for (i = 0; i < n; i = j) {
        size_t keep;
        for (j = i + 1; j < n && key[j] == key[i]; j++)
            ;
        /* within one key run: each foot against the samples before it in the run */
        for (keep = i; keep < j; keep++) {
            size_t m;
            uint32_t a = idx[keep];
            if (a < first || drop[a])
                continue;
            for (m = i; m < j; m++) {
                uint32_t b = idx[m];
                if (b < a && !drop[b] && L[b] == L[a] && same_bucket(P + 3 * (size_t)a, P + 3 * (size_t)b, cell)) {
                    drop[a] = 1;
                    if (G[a] < G[b])
                        G[b] = G[a];
                    break;
                }
            }
        }
    }
    for (i = out = 0; i < n; i++) {
        if (drop[i])
            continue;
        if (out != i) {
            memcpy(P + 3 * out, P + 3 * i, 3 * sizeof *P);
            L[out] = L[i];
            G[out] = G[i];
        }
        out++;
    }
    pts->len = lab->len = gap->len = out;
done:
    svam__free(ctx, key);
    svam__free(ctx, idx);
    svam__free(ctx, drop);
    return st;
}

svam_status svam__sample_feet(svam_ctx *ctx, const svam__sample_scene *sc, double radius,
                              svam__vec *pts, svam__vec *lab, svam__vec *gap)
{
    size_t i, n = pts->len;
    svam_status st = SVAM_OK;
    double far = HUGE_VAL;
    while (gap->len < n && !st)
        st = svam__vec_push(ctx, gap, &far, 1);
    for (i = 0; i < n && !st; i++) {
        foot_query f, back;
        double box[6], p[3], d;
        int k;
        memcpy(p, (const double *)pts->data + 3 * i, sizeof p);
        for (k = 0; k < 3; k++)
            box[k] = p[k] - radius, box[k + 3] = p[k] + radius;
        f.sc = sc, f.p = p, f.label = SVAM__VEC_AT(lab, int32_t, i), f.only = -1;
        f.best_d2 = radius * radius, f.best_label = -1;
        st = svam__bvh_query(ctx, sc->bvh, box, foot_hit, &f);
        if (st || f.best_label < 0)
            continue;
        /* only mutual closest points, i.e. faces facing each other across the gap: a
         * point on a side face next to the gap would have its foot on the other
         * component's edge, with no mirror image of its own */
        d = sqrt(f.best_d2);
        back.sc = sc, back.p = f.foot, back.label = -1, back.only = f.label;
        back.best_d2 = f.best_d2 * 1.0001, back.best_label = -1;
        for (k = 0; k < 3; k++)
            box[k] = f.foot[k] - d, box[k + 3] = f.foot[k] + d;
        st = svam__bvh_query(ctx, sc->bvh, box, foot_hit, &back);
        if (st || back.best_label < 0 || back.best_d2 < 0.98 * f.best_d2)
            continue;
        {
            double *gi = &SVAM__VEC_AT(gap, double, i);
            if (d < *gi)
                *gi = d;
            st = push_pt(ctx, pts, lab, f.foot, f.best_label);
            if (!st)
                st = svam__vec_push(ctx, gap, &d, 1);
        }
    }
    if (!st && pts->len > n)
        st = drop_coincident_feet(ctx, n, 1e-7 * radius, pts, lab, gap);
    return st;
}
