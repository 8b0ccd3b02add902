/* voronoi/sort.c — BRIO insertion order with Hilbert-curve sorting inside each round.
 * Based on: Amenta, Choi & Rote 2003 (biased randomized insertion order); Skilling 2004
 * ("Programming the Hilbert curve", transpose form of the Hilbert index). */
#include "voronoi/internal.h"
#include <math.h>

/* Skilling's transform of axes to the "transposed" Hilbert index, then bit interleave
 * (branch-free: the branches of the textbook form are unpredictable on random input). */
uint64_t svam__hilbert3(uint32_t x, uint32_t y, uint32_t z, int bits)
{
    uint32_t X[3], p, t, m;
    int i, b;
    X[0] = x;
    X[1] = y;
    X[2] = z;
    for (b = bits - 1; b > 0; b--) {
        p = (1u << b) - 1;
        for (i = 0; i < 3; i++) {
            m = 0u - ((X[i] >> b) & 1u);   /* all ones when bit b of X[i] is set */
            X[0] ^= p & m;                 /* set: invert the low bits of X[0] */
            t = (X[0] ^ X[i]) & p & ~m;    /* clear: exchange the low bits */
            X[0] ^= t;
            X[i] ^= t;
        }
    }
    X[1] ^= X[0];
    X[2] ^= X[1];
    t = 0;
    for (b = bits - 1; b > 0; b--)
        t ^= (0u - ((X[2] >> b) & 1u)) & ((1u << b) - 1);
    for (i = 0; i < 3; i++)
        X[i] ^= t;
    return svam__spread3(X[0]) << 2 | svam__spread3(X[1]) << 1 | svam__spread3(X[2]);
}

/* LSD radix sort of (key, val) pairs on keys of 11·passes bits, 11 bits a pass; the
 * result is in k, v after an even number of passes, in k2, v2 after an odd one. */
static void radix_sort(uint64_t *k, uint32_t *v, uint64_t *k2, uint32_t *v2, size_t n,
                       int passes)
{
    size_t cnt[2048];
    int pass;
    for (pass = 0; pass < passes; pass++) {
        int sh = 11 * pass;
        size_t i, sum = 0;
        uint64_t *tk;
        uint32_t *tv;
        memset(cnt, 0, sizeof cnt);
        for (i = 0; i < n; i++)
            cnt[(k[i] >> sh) & 2047u]++;
        for (i = 0; i < 2048; i++) {
            size_t c = cnt[i];
            cnt[i] = sum;
            sum += c;
        }
        for (i = 0; i < n; i++) {
            size_t d = cnt[(k[i] >> sh) & 2047u]++;
            k2[d] = k[i];
            v2[d] = v[i];
        }
        tk = k; k = k2; k2 = tk;
        tv = v; v = v2; v2 = tv;
    }
}

static uint64_t rng_next(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    *s = x;
    return x;
}

svam_status svam__brio_order(svam_ctx *ctx, const double *pts, size_t n, uint32_t *order)
{
    double lo[3], hi[3], ext = 0, sc;
    uint64_t *key = NULL, *k2 = NULL, rng = 0x9E3779B97F4A7C15ull;
    uint32_t *v2 = NULL, *kv = NULL;
    size_t i, end;
    int a, bits, passes;
    if (n == 0)
        return SVAM_OK;
    key = svam__malloc_array(ctx, n, sizeof *key);
    k2 = svam__malloc_array(ctx, n, sizeof *k2);
    v2 = svam__malloc_array(ctx, n, sizeof *v2);
    kv = svam__malloc_array(ctx, n, sizeof *kv);
    if (!key || !k2 || !v2 || !kv) {
        svam__free(ctx, key);
        svam__free(ctx, k2);
        svam__free(ctx, v2);
        svam__free(ctx, kv);
        return svam__nomem(ctx, "Hilbert sort keys");
    }
    for (a = 0; a < 3; a++)
        lo[a] = hi[a] = pts[a];
    for (i = 0; i < n; i++)
        for (a = 0; a < 3; a++) {
            double x = pts[3 * i + a];
            if (x < lo[a]) lo[a] = x;
            if (x > hi[a]) hi[a] = x;
        }
    for (a = 0; a < 3; a++)
        if (hi[a] - lo[a] > ext)
            ext = hi[a] - lo[a];
    /* the round of n points needs about 2^(2·bits) cells on a surface, 2^(3·bits) in a
     * volume: bits = log2(n)/2 + 2 leaves few points per cell (their order is random) */
    for (bits = 4; bits < 21 && (uint64_t)1 << (2 * bits - 4) < (uint64_t)n; bits++)
        ;
    sc = ext > 0 ? (double)((1u << bits) - 1) / ext : 0;
    /* deterministic shuffle (Fisher–Yates with a fixed xorshift seed) */
    for (i = 0; i < n; i++)
        order[i] = (uint32_t)i;
    for (i = n - 1; i > 0; i--) {
        size_t j = (size_t)(rng_next(&rng) % (uint64_t)(i + 1));
        uint32_t t = order[i];
        order[i] = order[j];
        order[j] = t;
    }
    /* rounds [m, end) with m = end/8 ... the first round is the smallest */
    end = n;
    while (end > 0) {
        size_t m = end / 8;
        if (end < 256)
            m = 0;
        for (i = m; i < end; i++) {
            const double *p = pts + 3 * (size_t)order[i];
            uint32_t q[3];
            for (a = 0; a < 3; a++) {
                double t = floor((p[a] - lo[a]) * sc), top = (double)((1u << bits) - 1);
                q[a] = t < 0 ? 0u : t > top ? (1u << bits) - 1 : (uint32_t)t;
            }
            key[i - m] = svam__hilbert3(q[0], q[1], q[2], bits);
            kv[i - m] = order[i];
        }
        passes = (3 * bits + 10) / 11;
        radix_sort(key, kv, k2, v2, end - m, passes);
        memcpy(order + m, passes % 2 ? v2 : kv, (end - m) * sizeof *order);
        end = m;
    }
    svam__free(ctx, key);
    svam__free(ctx, k2);
    svam__free(ctx, v2);
    svam__free(ctx, kv);
    return SVAM_OK;
}
