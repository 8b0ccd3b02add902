/* fem/order.c — numbering of the free unknowns along a Morton (Z-order) curve, so that
 * neighbouring unknowns have nearby indices whatever the mesher's vertex order: better cache
 * use in every sparse kernel and better Gauss–Seidel blocks in the AMG smoother.
 * Based on: Morton 1966 (bit-interleaved space-filling order); LSD radix sort. */
#include "fem/internal.h"

#define MORTON_BITS 21
#define RADIX_BITS 11
#define RADIX_PASSES 6 /* 6 × 11 >= 3 × 21 */

static uint64_t quantize(double x, double lo, double scale)
{
    double t = (x - lo) * scale;
    if (!(t >= 0.0))
        t = 0.0; /* also NaN: the orientation check reports such meshes later */
    if (t > (double)((1u << MORTON_BITS) - 1))
        t = (double)((1u << MORTON_BITS) - 1);
    return (uint64_t)t;
}

static void bounding_box(const svam_tetmesh *m, const uint32_t *idx, size_t n, double lo[3],
                         double scale[3])
{
    double hi[3];
    size_t i;
    int a;
    for (a = 0; a < 3; a++) {
        lo[a] = n ? m->V[3 * (size_t)idx[0] + a] : 0.0;
        hi[a] = lo[a];
    }
    for (i = 0; i < n; i++)
        for (a = 0; a < 3; a++) {
            double x = m->V[3 * (size_t)idx[i] + a];
            if (x < lo[a])
                lo[a] = x;
            if (x > hi[a])
                hi[a] = x;
        }
    for (a = 0; a < 3; a++)
        scale[a] = hi[a] > lo[a] ? (double)((1u << MORTON_BITS) - 1) / (hi[a] - lo[a]) : 0.0;
}

/* Stable sort of (key, idx) by key; ties keep the increasing vertex order. */
static void radix_sort(uint64_t *key, uint32_t *idx, uint64_t *k2, uint32_t *i2, size_t n)
{
    size_t cnt[1u << RADIX_BITS], i;
    int pass;
    for (pass = 0; pass < RADIX_PASSES; pass++) {
        int sh = pass * RADIX_BITS;
        size_t sum = 0;
        uint64_t *tk;
        uint32_t *ti;
        memset(cnt, 0, sizeof cnt);
        for (i = 0; i < n; i++)
            cnt[(key[i] >> sh) & ((1u << RADIX_BITS) - 1)]++;
        for (i = 0; i < (1u << RADIX_BITS); i++) {
            size_t c = cnt[i];
            cnt[i] = sum;
            sum += c;
        }
        for (i = 0; i < n; i++) {
            size_t d = cnt[(key[i] >> sh) & ((1u << RADIX_BITS) - 1)]++;
            k2[d] = key[i];
            i2[d] = idx[i];
        }
        tk = key, key = k2, k2 = tk;
        ti = idx, idx = i2, i2 = ti;
    }
    /* RADIX_PASSES is even: the result is back in the caller's arrays */
}

svam_status svam__morton_number(svam_ctx *ctx, const svam_tetmesh *m, uint32_t *map,
                                size_t *nfree)
{
    size_t v, n = 0, i, cap = m->nv ? m->nv : 1;
    uint64_t *key = (uint64_t *)svam__malloc_array(ctx, cap, sizeof(uint64_t));
    uint64_t *k2 = (uint64_t *)svam__malloc_array(ctx, cap, sizeof(uint64_t));
    uint32_t *idx = (uint32_t *)svam__malloc_array(ctx, cap, sizeof(uint32_t));
    uint32_t *i2 = (uint32_t *)svam__malloc_array(ctx, cap, sizeof(uint32_t));
    double lo[3], scale[3];
    svam_status st = SVAM_OK;
    if (!key || !k2 || !idx || !i2) {
        st = svam__nomem(ctx, "fem unknown numbering");
        goto done;
    }
    for (v = 0; v < m->nv; v++)
        if (map[v] != SVAM__NONE)
            idx[n++] = (uint32_t)v;
    bounding_box(m, idx, n, lo, scale);
    for (i = 0; i < n; i++) {
        const double *x = m->V + 3 * (size_t)idx[i];
        key[i] = svam__spread3(quantize(x[0], lo[0], scale[0])) |
                 svam__spread3(quantize(x[1], lo[1], scale[1])) << 1 |
                 svam__spread3(quantize(x[2], lo[2], scale[2])) << 2;
    }
    radix_sort(key, idx, k2, i2, n);
    for (i = 0; i < n; i++)
        map[idx[i]] = (uint32_t)i;
    *nfree = n;
done:
    svam__free(ctx, key);
    svam__free(ctx, k2);
    svam__free(ctx, idx);
    svam__free(ctx, i2);
    return st;
}
