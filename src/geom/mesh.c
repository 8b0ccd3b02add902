/* geom/mesh.c — mesh basics: bbox, signed volume, stable radix sort, exact weld, edge
 * topology (sorted half-edges), shells by union-find, a point inside a closed mesh.
 * Based on: LSD radix sort (Knuth, TAOCP vol. 3, 5.2.5); Neumaier's improved Kahan
 * summation (Neumaier 1974); union-find with path halving (Tarjan & van Leeuwen 1984);
 * Möller & Trumbore 1997 (ray–triangle intersection). */
#include "internal.h"
#include <math.h>

/* ---- bbox and volume ---------------------------------------------------------------- */

void svam__tri_box(const svam_mesh *m, size_t t, double box[6])
{
    const double *p = m->V + 3 * (size_t)m->T[3 * t];
    int c, k;
    for (k = 0; k < 3; k++)
        box[k] = box[k + 3] = p[k];
    for (c = 1; c < 3; c++) {
        p = m->V + 3 * (size_t)m->T[3 * t + (size_t)c];
        for (k = 0; k < 3; k++) {
            if (p[k] < box[k])
                box[k] = p[k];
            if (p[k] > box[k + 3])
                box[k + 3] = p[k];
        }
    }
}

void svam__box_grow(double box[6], const double add[6])
{
    int k;
    for (k = 0; k < 3; k++) {
        if (add[k] < box[k])
            box[k] = add[k];
        if (add[k + 3] > box[k + 3])
            box[k + 3] = add[k + 3];
    }
}

void svam_mesh_bbox(const svam_mesh *m, double bbox[6])
{
    size_t t;
    int k;
    for (k = 0; k < 6; k++)
        bbox[k] = 0.0;
    for (t = 0; t < m->nt; t++) {
        double tb[6];
        svam__tri_box(m, t, t ? tb : bbox);
        if (t)
            svam__box_grow(bbox, tb);
    }
}

void svam__sum_add(double *s, double x)
{
    double t = s[0] + x;
    if (fabs(s[0]) >= fabs(x))
        s[1] += (s[0] - t) + x;
    else
        s[1] += (x - t) + s[0];
    s[0] = t;
}

double svam__det_rel(const double *a, const double *b, const double *c, const double *o)
{
    double ax = a[0] - o[0], ay = a[1] - o[1], az = a[2] - o[2];
    double bx = b[0] - o[0], by = b[1] - o[1], bz = b[2] - o[2];
    double cx = c[0] - o[0], cy = c[1] - o[1], cz = c[2] - o[2];
    return ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
}

/* ---- exact sums of determinants -------------------------------------------------- */

#define XSUM_MIN_EXP (-1120) /* weight of limb 0's lowest bit: below every double */
#define XSUM_LIMB_BITS 32
#define XSUM_MASK 0xFFFFFFFFu
#define XSUM_RENORM (1u << 24) /* adds between carry propagations: limbs stay < 2^57 */

void svam__xsum_init(svam__xsum *x) { memset(x, 0, sizeof *x); }

/* carry propagation: every limb but the top one into [0, 2^32) */
static void xsum_normalize(svam__xsum *x)
{
    int i;
    for (i = 0; i < SVAM__XSUM_LIMBS - 1; i++) {
        int64_t c = x->limb[i] / ((int64_t)1 << XSUM_LIMB_BITS);
        int64_t r = x->limb[i] - c * ((int64_t)1 << XSUM_LIMB_BITS);
        if (r < 0)
            r += (int64_t)1 << XSUM_LIMB_BITS, c--;
        x->limb[i] = r;
        x->limb[i + 1] += c;
    }
    x->adds = 0;
}

/* add a finite double exactly: its 53-bit integer significand spread over three limbs */
static void xsum_add(svam__xsum *x, double d)
{
    uint64_t b, m, lo, rest;
    unsigned e, p, idx, off;
    int64_t sg;
    if (d == 0.0)
        return;
    memcpy(&b, &d, sizeof b);
    e = (unsigned)((b >> 52) & 0x7FF);
    m = (b & (((uint64_t)1 << 52) - 1)) | (e ? (uint64_t)1 << 52 : 0);
    p = (e ? e : 1u) + (unsigned)(-1075 - XSUM_MIN_EXP);
    idx = p / XSUM_LIMB_BITS;
    off = p % XSUM_LIMB_BITS;
    lo = (m << off) & XSUM_MASK;
    rest = (m >> 1) >> (XSUM_LIMB_BITS - 1 - off); /* m·2^off / 2^32, also for off = 0 */
    sg = (b >> 63) ? -1 : 1;
    x->limb[idx] += sg * (int64_t)lo;
    x->limb[idx + 1] += sg * (int64_t)(rest & XSUM_MASK);
    x->limb[idx + 2] += sg * (int64_t)(rest >> XSUM_LIMB_BITS);
    if (++x->adds == XSUM_RENORM)
        xsum_normalize(x);
}

/* Veltkamp split: a = hi + lo with 26-bit halves */
static void split(double a, double *hi, double *lo)
{
    double c = 134217729.0 * a; /* 2^27 + 1 */
    *hi = c - (c - a);
    *lo = a - *hi;
}

/* Dekker's product of pre-split operands: a·b = p + e exactly (no FMA contraction: the
 * build uses -ffp-contract=off) */
static double two_product_split(double a, const double *as, double b, const double *bs,
                                double *e)
{
    double p = a * b;
    *e = as[1] * bs[1] - (((p - as[0] * bs[0]) - as[1] * bs[0]) - as[0] * bs[1]);
    return p;
}

/* add sign·a·b·c exactly (as, bs, cs: the splits of a, b, c) */
static void xsum_add_product3(svam__xsum *x, double a, const double *as, double b,
                              const double *bs, double c, const double *cs, double sign)
{
    double p, e, q0, q1, r0, r1, ps[2], es[2];
    p = two_product_split(a, as, b, bs, &e);
    split(p, &ps[0], &ps[1]);
    q0 = two_product_split(p, ps, c, cs, &q1);
    xsum_add(x, sign * q0);
    xsum_add(x, sign * q1);
    if (e != 0.0) {
        split(e, &es[0], &es[1]);
        r0 = two_product_split(e, es, c, cs, &r1);
        xsum_add(x, sign * r0);
        xsum_add(x, sign * r1);
    }
}

void svam__xsum_add_det(svam__xsum *x, const double *a, const double *b, const double *c)
{
    double sa[3][2], sb[3][2], sc[3][2];
    int k;
    for (k = 0; k < 3; k++) {
        split(a[k], &sa[k][0], &sa[k][1]);
        split(b[k], &sb[k][0], &sb[k][1]);
        split(c[k], &sc[k][0], &sc[k][1]);
    }
    xsum_add_product3(x, a[0], sa[0], b[1], sb[1], c[2], sc[2], 1.0);
    xsum_add_product3(x, a[0], sa[0], b[2], sb[2], c[1], sc[1], -1.0);
    xsum_add_product3(x, a[1], sa[1], b[0], sb[0], c[2], sc[2], -1.0);
    xsum_add_product3(x, a[1], sa[1], b[2], sb[2], c[0], sc[0], 1.0);
    xsum_add_product3(x, a[2], sa[2], b[0], sb[0], c[1], sc[1], 1.0);
    xsum_add_product3(x, a[2], sa[2], b[1], sb[1], c[0], sc[0], -1.0);
}

void svam__xsum_merge(svam__xsum *dst, const svam__xsum *src)
{
    svam__xsum s = *src;
    int i;
    xsum_normalize(&s);
    xsum_normalize(dst);
    for (i = 0; i < SVAM__XSUM_LIMBS; i++)
        dst->limb[i] += s.limb[i];
    xsum_normalize(dst);
}

static int top_bit(uint64_t v)
{
    int n = -1;
    while (v) {
        v >>= 1;
        n++;
    }
    return n;
}

double svam__xsum_round(const svam__xsum *src)
{
    svam__xsum x = *src;
    int i, h, lead, neg;
    uint64_t v, sticky = 0, l1, l2;
    xsum_normalize(&x);
    neg = x.limb[SVAM__XSUM_LIMBS - 1] < 0;
    if (neg) { /* magnitude: negate and normalise again */
        for (i = 0; i < SVAM__XSUM_LIMBS; i++)
            x.limb[i] = -x.limb[i];
        xsum_normalize(&x);
    }
    for (h = SVAM__XSUM_LIMBS - 1; h >= 0 && x.limb[h] == 0; h--)
        ;
    if (h < 0)
        return 0.0;
    /* the 64 bits below the leading one, the rest folded into a sticky bit, then one
     * correctly rounded conversion */
    lead = top_bit((uint64_t)x.limb[h]);
    l1 = h >= 1 ? (uint64_t)x.limb[h - 1] : 0;
    l2 = h >= 2 ? (uint64_t)x.limb[h - 2] : 0;
    v = ((uint64_t)x.limb[h] << (63 - lead)) | (l1 << (31 - lead)) | (l2 >> (lead + 1));
    sticky = l2 & ((((uint64_t)1) << (lead + 1)) - 1);
    for (i = h - 3; i >= 0 && !sticky; i--)
        sticky = (uint64_t)x.limb[i];
    if (sticky)
        v |= 1;
    {
        double r = ldexp((double)v, XSUM_LIMB_BITS * (h - 2) + XSUM_MIN_EXP + lead + 1);
        return neg ? -r : r;
    }
}

int svam__exact_range(const svam_mesh *m)
{
    size_t i;
    for (i = 0; i < 3 * m->nv; i++) {
        double a = fabs(m->V[i]);
        if (a != 0.0 && !(a >= 0x1p-300 && a <= 0x1p300))
            return 0;
    }
    return 1;
}

double svam_mesh_volume(const svam_mesh *m)
{
    double bb[6], o[3];
    double s[2] = {0.0, 0.0};
    size_t t;
    int k;
    if (svam__exact_range(m)) {
        svam__xsum x;
        svam__xsum_init(&x);
        for (t = 0; t < m->nt; t++) {
            const uint32_t *f = m->T + 3 * t;
            svam__xsum_add_det(&x, m->V + 3 * (size_t)f[0], m->V + 3 * (size_t)f[1],
                               m->V + 3 * (size_t)f[2]);
        }
        return svam__xsum_round(&x) / 6.0;
    }
    svam_mesh_bbox(m, bb);
    for (k = 0; k < 3; k++)
        o[k] = 0.5 * (bb[k] + bb[k + 3]);
    for (t = 0; t < m->nt; t++) {
        const uint32_t *f = m->T + 3 * t;
        svam__sum_add(s, svam__det_rel(m->V + 3 * (size_t)f[0], m->V + 3 * (size_t)f[1],
                                       m->V + 3 * (size_t)f[2], o));
    }
    return (s[0] + s[1]) / 6.0;
}

/* ---- radix sort --------------------------------------------------------------------- */

#define RADIX_BITS 11
#define RADIX_SIZE (1u << RADIX_BITS)

svam_status svam__radix_sort_u64(svam_ctx *ctx, uint64_t *keys, uint32_t *vals, size_t n)
{
    uint64_t *k2, *tk;
    uint32_t *v2, *cnt, *tv;
    unsigned npass = 0, p;
    size_t i;
    int swapped = 0;
    uint64_t bits = 0;
    if (n < 2)
        return SVAM_OK;
    for (i = 0; i < n; i++) /* the digits in use: passes over zero high digits are skipped */
        bits |= keys[i];
    while (npass * RADIX_BITS < 64 && (bits >> (npass * RADIX_BITS)) != 0)
        npass++;
    k2 = (uint64_t *)svam__malloc_array(ctx, n, sizeof *k2);
    v2 = (uint32_t *)svam__malloc_array(ctx, n, sizeof *v2);
    cnt = (uint32_t *)svam__calloc(ctx, (size_t)RADIX_SIZE * (npass ? npass : 1), sizeof *cnt);
    if (!k2 || !v2 || !cnt) {
        svam__free(ctx, k2);
        svam__free(ctx, v2);
        svam__free(ctx, cnt);
        return svam__nomem(ctx, "radix sort");
    }
    /* all digit histograms in one read of the keys */
    for (i = 0; i < n; i++)
        for (p = 0; p < npass; p++)
            cnt[p * RADIX_SIZE + ((keys[i] >> (p * RADIX_BITS)) & (RADIX_SIZE - 1))]++;
    for (p = 0; p < npass; p++) {
        uint32_t *c = cnt + p * RADIX_SIZE, sum = 0;
        unsigned shift = p * RADIX_BITS;
        size_t d;
        if (c[(keys[0] >> shift) & (RADIX_SIZE - 1)] == n)
            continue; /* one digit value only: the pass would not move anything */
        for (d = 0; d < RADIX_SIZE; d++) {
            uint32_t x = c[d];
            c[d] = sum;
            sum += x;
        }
        for (i = 0; i < n; i++) {
            uint32_t at = c[(keys[i] >> shift) & (RADIX_SIZE - 1)]++;
            k2[at] = keys[i];
            v2[at] = vals[i];
        }
        tk = keys, keys = k2, k2 = tk;
        tv = vals, vals = v2, v2 = tv;
        swapped = !swapped;
    }
    if (swapped) { /* the result is in the scratch arrays: copy it home */
        memcpy(k2, keys, n * sizeof *keys);
        memcpy(v2, vals, n * sizeof *vals);
        tk = keys, keys = k2, k2 = tk;
        tv = vals, vals = v2, v2 = tv;
    }
    svam__free(ctx, k2);
    svam__free(ctx, v2);
    svam__free(ctx, cnt);
    return SVAM_OK;
}

/* stable insertion sort of idx[0..n) by key[idx] (small n) */
static void insertion_by_key(uint32_t *idx, size_t n, const uint64_t *key)
{
    size_t i, j;
    for (i = 1; i < n; i++) {
        uint32_t x = idx[i];
        for (j = i; j > 0 && key[idx[j - 1]] > key[x]; j--)
            idx[j] = idx[j - 1];
        idx[j] = x;
    }
}

/* stable sort of a long bucket: radix on a copy of its keys */
static svam_status radix_by_key(svam_ctx *ctx, uint32_t *idx, size_t n, const uint64_t *key)
{
    uint64_t *k = (uint64_t *)svam__malloc_array(ctx, n, sizeof *k);
    size_t i;
    svam_status st;
    if (!k)
        return svam__nomem(ctx, "sort");
    for (i = 0; i < n; i++)
        k[i] = key[idx[i]];
    st = svam__radix_sort_u64(ctx, k, idx, n);
    svam__free(ctx, k);
    return st;
}

svam_status svam__bucket_sort(svam_ctx *ctx, const uint32_t *bucket, const uint64_t *key,
                              size_t n, size_t nbuckets, uint32_t *order)
{
    uint32_t *start = (uint32_t *)svam__calloc(ctx, nbuckets + 1, sizeof *start);
    size_t i, b;
    svam_status st = SVAM_OK;
    if (!start)
        return svam__nomem(ctx, "sort");
    for (i = 0; i < n; i++)
        start[bucket[i] + 1]++;
    for (b = 0; b < nbuckets; b++)
        start[b + 1] += start[b];
    for (i = 0; i < n; i++) /* scatter in index order: stable */
        order[start[bucket[i]]++] = (uint32_t)i;
    for (b = nbuckets; b > 0; b--)
        start[b] = start[b - 1];
    start[0] = 0;
    for (b = 0; b < nbuckets && st == SVAM_OK; b++) {
        size_t len = start[b + 1] - start[b];
        if (len <= 32)
            insertion_by_key(order + start[b], len, key);
        else
            st = radix_by_key(ctx, order + start[b], len, key);
    }
    svam__free(ctx, start);
    return st;
}

uint64_t svam__double_key(double x)
{
    uint64_t b;
    if (x == 0.0)
        x = 0.0; /* -0.0 and +0.0 are the same coordinate */
    memcpy(&b, &x, sizeof b);
    return (b >> 63) ? ~b : (b | ((uint64_t)1 << 63));
}

/* ---- validation and weld ------------------------------------------------------------ */

svam_status svam__mesh_validate(svam_ctx *ctx, const svam_mesh *m)
{
    size_t i;
    if (!m || (m->nt && !m->T) || (m->nv && !m->V))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "mesh with NULL arrays");
    if (m->nv >= (size_t)UINT32_MAX || m->nt > (size_t)UINT32_MAX / 3)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "mesh too large (%zu vertices, %zu triangles)",
                          m->nv, m->nt);
    for (i = 0; i < 3 * m->nv; i++)
        if (!isfinite(m->V[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "vertex %zu has a non-finite coordinate",
                              i / 3);
    for (i = 0; i < 3 * m->nt; i++)
        if (m->T[i] >= m->nv)
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "triangle %zu uses vertex %lu but the mesh has %zu vertices", i / 3,
                              (unsigned long)m->T[i], m->nv);
    return SVAM_OK;
}

static int same_point(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* A fixed 64-bit mix of the three coordinate keys (equal points, equal hashes; the hash
 * only groups candidates, equality is decided on the coordinates). */
static uint64_t point_hash(const double *p)
{
    uint64_t h = 0x9E3779B97F4A7C15ull;
    int k;
    for (k = 0; k < 3; k++) {
        h ^= svam__double_key(p[k]);
        h *= 0xBF58476D1CE4E5B9ull;
        h ^= h >> 31;
        h *= 0x94D049BB133111EBull;
        h ^= h >> 29;
    }
    return h;
}

/* vid[v] = smallest index with the same coordinates as v: open addressing over the
 * vertices in index order (the first of each position claims its slot), so the result
 * does not depend on the table layout */
static svam_status weld_groups(svam_ctx *ctx, const double *V, size_t nv, uint32_t *vid)
{
    size_t size = 16, mask, v;
    uint32_t *slot;
    while (size < 2 * nv)
        size *= 2;
    mask = size - 1;
    slot = (uint32_t *)svam__malloc_array(ctx, size, sizeof *slot);
    if (!slot)
        return svam__nomem(ctx, "weld");
    memset(slot, 0xFF, size * sizeof *slot);
    for (v = 0; v < nv; v++) {
        size_t h = (size_t)point_hash(V + 3 * v) & mask;
        while (slot[h] != SVAM_NONE && !same_point(V + 3 * (size_t)slot[h], V + 3 * v))
            h = (h + 1) & mask;
        if (slot[h] == SVAM_NONE)
            slot[h] = (uint32_t)v;
        vid[v] = slot[h];
    }
    svam__free(ctx, slot);
    return SVAM_OK;
}

svam_status svam__weld_exact(svam_ctx *ctx, const double *V, size_t nv, uint32_t **vid_out,
                             uint32_t **rep_out, size_t *nu_out)
{
    uint32_t *vid, *rep;
    size_t i, nu = 0;
    svam_status st;
    *vid_out = *rep_out = NULL;
    *nu_out = 0;
    vid = (uint32_t *)svam__malloc_array(ctx, nv, sizeof *vid);
    if (!vid)
        return svam__nomem(ctx, "weld");
    st = weld_groups(ctx, V, nv, vid);
    if (st != SVAM_OK) {
        svam__free(ctx, vid);
        return st;
    }
    for (i = 0; i < nv; i++)
        if (vid[i] == i)
            nu++;
    rep = (uint32_t *)svam__malloc_array(ctx, nu, sizeof *rep);
    if (!rep) {
        svam__free(ctx, vid);
        return svam__nomem(ctx, "weld");
    }
    nu = 0;
    for (i = 0; i < nv; i++) {
        if (vid[i] == i) {
            rep[nu] = (uint32_t)i;
            vid[i] = (uint32_t)nu++;
        } else {
            vid[i] = vid[vid[i]]; /* the representative is earlier: already renumbered */
        }
    }
    *vid_out = vid;
    *rep_out = rep;
    *nu_out = nu;
    return SVAM_OK;
}

/* ---- union-find --------------------------------------------------------------------- */

svam_status svam__uf_init(svam_ctx *ctx, svam__uf *uf, size_t n)
{
    size_t i;
    uf->n = n;
    uf->parent = (uint32_t *)svam__malloc_array(ctx, n, sizeof *uf->parent);
    if (!uf->parent)
        return svam__nomem(ctx, "union-find");
    for (i = 0; i < n; i++)
        uf->parent[i] = (uint32_t)i;
    return SVAM_OK;
}

uint32_t svam__uf_find(svam__uf *uf, uint32_t x)
{
    while (uf->parent[x] != x) {
        uf->parent[x] = uf->parent[uf->parent[x]];
        x = uf->parent[x];
    }
    return x;
}

void svam__uf_union(svam__uf *uf, uint32_t a, uint32_t b)
{
    a = svam__uf_find(uf, a);
    b = svam__uf_find(uf, b);
    if (a < b)
        uf->parent[b] = a;
    else if (b < a)
        uf->parent[a] = b;
}

void svam__uf_free(svam_ctx *ctx, svam__uf *uf)
{
    svam__free(ctx, uf->parent);
    uf->parent = NULL;
    uf->n = 0;
}

/* ---- topology ----------------------------------------------------------------------- */

void svam__topo_free(svam_ctx *ctx, svam__topo *t)
{
    svam__free(ctx, t->vid);
    svam__free(ctx, t->rep);
    svam__free(ctx, t->tw);
    svam__free(ctx, t->cdeg);
    svam__free(ctx, t->he);
    svam__free(ctx, t->edge);
    svam__free(ctx, t->shell);
    memset(t, 0, sizeof *t);
}

/* endpoints of half-edge h as (smaller, larger) welded id */
static void he_key(const svam__topo *tp, uint32_t h, uint32_t *lo, uint32_t *hi)
{
    uint32_t a = SVAM__HE_FROM(tp, h), b = SVAM__HE_TO(tp, h);
    *lo = a < b ? a : b;
    *hi = a < b ? b : a;
}

static svam_status group_edges(svam_ctx *ctx, svam__topo *tp)
{
    size_t i, ne = 0;
    uint32_t lo, hi, plo = 0, phi = 0;
    for (i = 0; i < tp->nhe; i++, plo = lo, phi = hi) {
        he_key(tp, tp->he[i], &lo, &hi);
        ne += (i == 0 || lo != plo || hi != phi);
    }
    tp->edge = (uint32_t *)svam__malloc_array(ctx, ne + 1, sizeof *tp->edge);
    if (!tp->edge)
        return svam__nomem(ctx, "edge list");
    ne = 0;
    for (i = 0; i < tp->nhe; i++, plo = lo, phi = hi) {
        he_key(tp, tp->he[i], &lo, &hi);
        if (i == 0 || lo != plo || hi != phi)
            tp->edge[ne++] = (uint32_t)i;
    }
    tp->edge[ne] = (uint32_t)tp->nhe;
    tp->ne = ne;
    return SVAM_OK;
}

/* half-edges ordered by (smaller, larger) endpoint, then by 3t+k: a counting sort on
 * the smaller endpoint, then the few half-edges of each vertex by the larger one */
static svam_status sort_half_edges(svam_ctx *ctx, svam__topo *tp)
{
    size_t t, n = 0, i;
    uint32_t *hes, *lo;
    uint64_t *hi;
    svam_status st;
    for (t = 0; t < tp->nt; t++)
        n += tp->cdeg[t] ? 0 : 3;
    hes = (uint32_t *)svam__malloc_array(ctx, n, sizeof *hes);
    lo = (uint32_t *)svam__malloc_array(ctx, n, sizeof *lo);
    hi = (uint64_t *)svam__malloc_array(ctx, n, sizeof *hi);
    tp->he = (uint32_t *)svam__malloc_array(ctx, n, sizeof *tp->he);
    if (!hes || !lo || !hi || !tp->he) {
        st = svam__nomem(ctx, "edge list");
        goto done;
    }
    n = 0;
    for (t = 0; t < tp->nt; t++) {
        int k;
        if (tp->cdeg[t])
            continue;
        for (k = 0; k < 3; k++) {
            uint32_t h = (uint32_t)(3 * t + (size_t)k), l, u;
            he_key(tp, h, &l, &u);
            hes[n] = h;
            lo[n] = l;
            hi[n++] = u;
        }
    }
    tp->nhe = n;
    st = svam__bucket_sort(ctx, lo, hi, n, tp->nu, tp->he);
    if (st == SVAM_OK) {
        for (i = 0; i < n; i++)
            tp->he[i] = hes[tp->he[i]];
        st = group_edges(ctx, tp);
    }
done:
    svam__free(ctx, hes);
    svam__free(ctx, lo);
    svam__free(ctx, hi);
    return st;
}

static svam_status find_shells(svam_ctx *ctx, svam__topo *tp)
{
    svam__uf uf;
    size_t e, t, ns = 0;
    svam_status st = svam__uf_init(ctx, &uf, tp->nt);
    if (st != SVAM_OK)
        return st;
    tp->shell = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *tp->shell);
    if (!tp->shell) {
        svam__uf_free(ctx, &uf);
        return svam__nomem(ctx, "shells");
    }
    for (e = 0; e < tp->ne; e++) {
        uint32_t i, t0 = tp->he[tp->edge[e]] / 3;
        for (i = tp->edge[e] + 1; i < tp->edge[e + 1]; i++)
            svam__uf_union(&uf, t0, tp->he[i] / 3);
    }
    /* roots are the smallest triangle of their set, so numbering in triangle order
     * gives shells ordered by their lowest triangle */
    for (t = 0; t < tp->nt; t++) {
        uint32_t r;
        if (tp->cdeg[t]) {
            tp->shell[t] = SVAM_NONE;
            continue;
        }
        r = svam__uf_find(&uf, (uint32_t)t);
        tp->shell[t] = (r == t) ? (uint32_t)ns++ : tp->shell[r];
    }
    tp->nshells = ns;
    svam__uf_free(ctx, &uf);
    return SVAM_OK;
}

svam_status svam__topo_build(svam_ctx *ctx, const svam_mesh *m, svam__topo *tp)
{
    size_t t;
    svam_status st;
    memset(tp, 0, sizeof *tp);
    st = svam__mesh_validate(ctx, m);
    if (st != SVAM_OK)
        return st;
    tp->nt = m->nt;
    st = svam__weld_exact(ctx, m->V, m->nv, &tp->vid, &tp->rep, &tp->nu);
    if (st != SVAM_OK)
        return st;
    tp->tw = (uint32_t *)svam__malloc_array(ctx, m->nt, 3 * sizeof *tp->tw);
    tp->cdeg = (unsigned char *)svam__malloc_array(ctx, m->nt, 1);
    if (!tp->tw || !tp->cdeg) {
        svam__topo_free(ctx, tp);
        return svam__nomem(ctx, "topology");
    }
    for (t = 0; t < 3 * m->nt; t++)
        tp->tw[t] = tp->vid[m->T[t]];
    for (t = 0; t < m->nt; t++) {
        const uint32_t *f = tp->tw + 3 * t;
        tp->cdeg[t] = (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]);
    }
    st = sort_half_edges(ctx, tp);
    if (st == SVAM_OK)
        st = find_shells(ctx, tp);
    if (st != SVAM_OK)
        svam__topo_free(ctx, tp);
    return st;
}

double svam_mesh_winding_number(const svam_mesh *m, const double p[3])
{
    double sum = 0;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        double a[3], b[3], c[3], la, lb, lc, det, den;
        int k;
        for (k = 0; k < 3; k++) {
            a[k] = m->V[3 * m->T[3 * t] + k] - p[k];
            b[k] = m->V[3 * m->T[3 * t + 1] + k] - p[k];
            c[k] = m->V[3 * m->T[3 * t + 2] + k] - p[k];
        }
        la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
              a[2] * (b[0] * c[1] - b[1] * c[0]);
        den = la * lb * lc + (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * lc +
              (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) * la +
              (c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) * lb;
        sum += 2.0 * atan2(det, den);
    }
    return sum / (4.0 * 3.14159265358979323846);
}

/* Ray from c along d: the nearest crossing of another triangle than skip (Möller–Trumbore),
 * HUGE_VAL when none. */
static double ray_hit(const svam_mesh *m, size_t skip, const double c[3], const double d[3])
{
    double tmin = HUGE_VAL;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                     *e = m->V + 3 * m->T[3 * t + 2];
        double e1[3], e2[3], p[3], q[3], s[3], det, inv, uu, vv, tt;
        int k;
        if (t == skip)
            continue;
        for (k = 0; k < 3; k++)
            e1[k] = b[k] - a[k], e2[k] = e[k] - a[k], s[k] = c[k] - a[k];
        p[0] = d[1] * e2[2] - d[2] * e2[1];
        p[1] = d[2] * e2[0] - d[0] * e2[2];
        p[2] = d[0] * e2[1] - d[1] * e2[0];
        det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
        if (det == 0)
            continue;
        inv = 1.0 / det;
        uu = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) * inv;
        if (uu < 0 || uu > 1)
            continue;
        q[0] = s[1] * e1[2] - s[2] * e1[1];
        q[1] = s[2] * e1[0] - s[0] * e1[2];
        q[2] = s[0] * e1[1] - s[1] * e1[0];
        vv = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) * inv;
        if (vv < 0 || uu + vv > 1)
            continue;
        tt = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inv;
        if (tt > 0 && tt < tmin)
            tmin = tt;
    }
    return tmin;
}

/* See geom/internal.h: from the centroid of a large triangle, half-way along the inward
 * normal to the next surface crossing; the first candidate (largest triangles first, up
 * to 16) whose point has winding number 1 wins. */
int svam__mesh_interior_point(const svam_mesh *m, double out[3])
{
    size_t tried, t, last = 0;
    double last_area = HUGE_VAL;
    for (tried = 0; tried < 16; tried++) {
        size_t best = m->nt;
        double best_area = -1, c[3], nrm[3] = {0, 0, 0}, nlen, hit;
        int k;
        for (t = 0; t < m->nt; t++) { /* the next largest triangle */
            const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                         *d = m->V + 3 * m->T[3 * t + 2];
            double x[3], area;
            int after_last;
            svam__tri_cross(a, b, d, x);
            area = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
            after_last = area < last_area || (area == last_area && t > last);
            if (after_last && area > best_area) {
                best_area = area, best = t;
                nrm[0] = x[0], nrm[1] = x[1], nrm[2] = x[2];
            }
        }
        if (best == m->nt)
            return 0;
        last_area = best_area, last = best;
        nlen = sqrt(best_area);
        if (!(nlen > 0))
            return 0;
        for (k = 0; k < 3; k++) {
            c[k] = (m->V[3 * m->T[3 * best] + k] + m->V[3 * m->T[3 * best + 1] + k] +
                    m->V[3 * m->T[3 * best + 2] + k]) / 3.0;
            nrm[k] = -nrm[k] / nlen; /* inward */
        }
        hit = ray_hit(m, best, c, nrm);
        if (!isfinite(hit))
            continue;
        for (k = 0; k < 3; k++)
            out[k] = c[k] + 0.5 * hit * nrm[k];
        if (svam_mesh_winding_number(m, out) > 0.5)
            return 1;
    }
    return 0;
}
