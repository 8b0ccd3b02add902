/* voronoi/clean.c — removes the short edges of the Voronoi interface complex by
 * half-edge collapses that keep every cell a closed embedded 2-manifold.
 * Based on: half-edge collapse ordered by edge length (Hoppe 1996, progressive meshes);
 * the link condition for collapses on 2-manifolds (Dey, Edelsbrunner, Guha, Nekhayev
 * 1999, "Topology preserving edge contraction"), applied per cell surface; feature
 * preservation by vertex classification (Garland & Heckbert 1997 boundary constraints);
 * exact tests of svam/predicates.h for degeneracy and intersection.
 * This file holds the collapses, their passes and the entry point; the exact safety and
 * clearance tests of a change are clean_guard.c's, the edge flips clean_flip.c's, the
 * compaction and statistics of the result clean_out.c's. */
#include "voronoi/internal.h"

#include <math.h>
#include <string.h>

#define NEEDLE_DEG 15.0
/* decimation keeps edges shorter than this fraction of their distance to the components */
#define DECIMATE_RATIO 0.5

typedef struct heap_item {
    double len;
    uint32_t u, v; /* u < v */
} heap_item;

static int tri_label_has(const cl_state *s, uint32_t t, int32_t c)
{
    return s->L[2 * t] == c || s->L[2 * t + 1] == c;
}

/* ---- heap of candidate edges ordered by (length, u, v) ------------------------------ */

static int item_less(const heap_item *a, const heap_item *b)
{
    if (a->len != b->len)
        return a->len < b->len;
    if (a->u != b->u)
        return a->u < b->u;
    return a->v < b->v;
}

static svam_status heap_push(cl_state *s, uint32_t u, uint32_t v)
{
    heap_item it, *h;
    size_t i;
    svam_status st;
    it.u = u < v ? u : v, it.v = u < v ? v : u;
    it.len = cl_dist(cl_vx(s, u), cl_vx(s, v));
    if ((st = svam__vec_push(s->ctx, &s->heap, &it, 1)))
        return svam__nomem(s->ctx, "clean heap");
    h = (heap_item *)s->heap.data;
    for (i = s->heap.len - 1; i > 0 && item_less(&it, &h[(i - 1) / 2]); i = (i - 1) / 2)
        h[i] = h[(i - 1) / 2];
    h[i] = it;
    return SVAM_OK;
}

static heap_item heap_pop(cl_state *s)
{
    heap_item *h = (heap_item *)s->heap.data, top = h[0], last = h[--s->heap.len];
    size_t i = 0, n = s->heap.len;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= n)
            break;
        if (c + 1 < n && item_less(&h[c + 1], &h[c]))
            c++;
        if (!item_less(&h[c], &last))
            break;
        h[i] = h[c], i = c;
    }
    if (n)
        h[i] = last;
    return top;
}

/* ---- vertex -> triangle lists -------------------------------------------------------- */

svam_status svam__clean_vlist_push(cl_state *s, uint32_t v, uint32_t t)
{
    if (s->vlen[v] == s->vcap[v]) {
        uint32_t cap = 2 * s->vcap[v] + 4, off = (uint32_t)s->pool.len;
        if (s->pool.len + cap > UINT32_MAX)
            return svam__fail(s->ctx, SVAM_E_LIMIT, "clean: adjacency too large");
        if (svam__vec_push(s->ctx, &s->pool, NULL, cap))
            return svam__nomem(s->ctx, "clean adjacency");
        memmove((uint32_t *)s->pool.data + off, (uint32_t *)s->pool.data + s->voff[v],
                s->vlen[v] * sizeof(uint32_t));
        s->voff[v] = off, s->vcap[v] = cap;
    }
    ((uint32_t *)s->pool.data)[s->voff[v] + s->vlen[v]++] = t;
    return SVAM_OK;
}

/* out = alive triangles around v (the list is compacted on the way). */
svam_status svam__clean_star(cl_state *s, uint32_t v, svam__vec *out)
{
    uint32_t *l = (uint32_t *)s->pool.data + s->voff[v], i, n = 0;
    for (i = 0; i < s->vlen[v]; i++)
        if (s->alive[l[i]] && cl_tri_has(s->T + 3 * (size_t)l[i], v))
            l[n++] = l[i];
    s->vlen[v] = n;
    out->len = 0;
    if (svam__vec_push(s->ctx, out, l, n))
        return svam__nomem(s->ctx, "clean star");
    return SVAM_OK;
}

/* ---- vertex classification ----------------------------------------------------------- */

/* Number of triangles of star st (of some vertex) containing vertex x. */
static int valence_in(const cl_state *s, const svam__vec *st, uint32_t x)
{
    size_t i;
    int n = 0;
    for (i = 0; i < st->len; i++)
        n += cl_tri_has(s->T + 3 * (size_t)SVAM__VEC_AT(st, uint32_t, i), x);
    return n;
}

static int is_feature_edge(const cl_state *s, const svam__vec *star_a, uint32_t a, uint32_t x)
{
    return valence_in(s, star_a, x) >= 3 || cl_popcount6(s->mask[a] & s->mask[x]) >= 2;
}

/* *corner = a never moves; *nfe = feature edges at a. Uses s->nbr. */
static svam_status classify(cl_state *s, uint32_t a, const svam__vec *star_a, int *corner,
                            int *nfe)
{
    int32_t cells[8];
    int ncells = 0, n = 0;
    size_t i, j;
    s->nbr.len = 0;
    for (i = 0; i < star_a->len; i++) {
        uint32_t t = SVAM__VEC_AT(star_a, uint32_t, i);
        int k;
        for (k = 0; k < 2; k++) {
            int32_t c = s->L[2 * t + k];
            int m, seen = 0;
            for (m = 0; m < ncells; m++)
                seen |= cells[m] == c;
            if (!seen && ncells < 8)
                cells[ncells++] = c;
        }
        for (k = 0; k < 3; k++) {
            uint32_t x = s->T[3 * t + k];
            int seen = x == a;
            for (j = 0; j < s->nbr.len && !seen; j++)
                seen = SVAM__VEC_AT(&s->nbr, uint32_t, j) == x;
            if (!seen && svam__vec_push(s->ctx, &s->nbr, &x, 1))
                return svam__nomem(s->ctx, "clean neighbours");
        }
    }
    for (j = 0; j < s->nbr.len; j++)
        n += is_feature_edge(s, star_a, a, SVAM__VEC_AT(&s->nbr, uint32_t, j));
    *nfe = n;
    *corner = ncells >= 4 || cl_popcount6(s->mask[a]) >= 3 || n == 1 || n >= 3;
    return SVAM_OK;
}

/* ---- the tests of one collapse a -> b ------------------------------------------------ */

/* Link condition on the surface of cell c: the vertices adjacent to both a and b on c's
 * surface are exactly the apexes of c's triangles on ab; and if b is on c's surface, ab
 * must be an edge of it. */
static int link_ok(const cl_state *s, uint32_t a, uint32_t b, int32_t c)
{
    const svam__vec *sa = &s->sa, *sb = &s->sb;
    size_t i, j;
    int b_in = 0, nab = 0;
    uint32_t apex[4];
    for (i = 0; i < sb->len; i++)
        b_in |= tri_label_has(s, SVAM__VEC_AT(sb, uint32_t, i), c);
    for (i = 0; i < sa->len; i++) {
        uint32_t t = SVAM__VEC_AT(sa, uint32_t, i);
        const uint32_t *tv = s->T + 3 * (size_t)t;
        if (tri_label_has(s, t, c) && cl_tri_has(tv, b)) {
            if (nab == 4)
                return 0;
            apex[nab++] = tv[0] != a && tv[0] != b ? tv[0] : tv[1] != a && tv[1] != b ? tv[1] : tv[2];
        }
    }
    if (!b_in)
        return 1;
    if (nab == 0)
        return 0;
    /* every common neighbour on c must be an apex */
    for (i = 0; i < sa->len; i++) {
        uint32_t t = SVAM__VEC_AT(sa, uint32_t, i);
        const uint32_t *tv = s->T + 3 * (size_t)t;
        int k;
        if (!tri_label_has(s, t, c) || cl_tri_has(tv, b))
            continue;
        for (k = 0; k < 3; k++) {
            uint32_t x = tv[k];
            int common = 0, is_apex = 0, m;
            if (x == a)
                continue;
            for (j = 0; j < sb->len && !common; j++) {
                uint32_t u = SVAM__VEC_AT(sb, uint32_t, j);
                common = tri_label_has(s, u, c) && cl_tri_has(s->T + 3 * (size_t)u, x);
            }
            for (m = 0; m < nab; m++)
                is_apex |= apex[m] == x;
            if (common && !is_apex)
                return 0;
        }
    }
    return 1;
}

static int same_set(const uint32_t *x, const uint32_t *y)
{
    return cl_tri_has(y, x[0]) && cl_tri_has(y, x[1]) && cl_tri_has(y, x[2]);
}

static int geometry_ok(const cl_state *s, uint32_t a, uint32_t b)
{
    size_t i, j;
    for (i = 0; i < s->chg.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->chg, uint32_t, i), nt[3], ot[3];
        cl_new_tri(s, t, a, b, nt);
        memcpy(ot, s->T + 3 * (size_t)t, sizeof ot);
        if (svam__collinear3(cl_vx(s, nt[0]), cl_vx(s, nt[1]), cl_vx(s, nt[2])))
            return 0;
        if (!cl_turn_ok(s, ot, nt, s->cos_cur))
            return 0;
        for (j = 0; j < s->sb.len; j++) {
            uint32_t u = SVAM__VEC_AT(&s->sb, uint32_t, j);
            if (!cl_tri_has(s->T + 3 * (size_t)u, a) && same_set(nt, s->T + 3 * (size_t)u))
                return 0;
        }
        for (j = 0; j < i; j++) {
            uint32_t mt[3];
            cl_new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, j), a, b, mt);
            if (same_set(nt, mt))
                return 0;
        }
    }
    return 1;
}


/* Grow the BVH boxes of triangle t to contain its current geometry. */
void svam__clean_bvh_grow(cl_state *s, uint32_t t)
{
    double nb[6];
    uint32_t pos = s->tpos[t], nd;
    double *bx = s->tbvh.box + 6 * (size_t)pos;
    cl_box_of(s, s->T + 3 * (size_t)t, 3, nb);
    svam__box_grow(bx, nb);
    for (nd = s->tleaf[pos]; nd != SVAM_NONE; nd = s->parent[nd])
        svam__box_grow(s->tbvh.nbox + 6 * (size_t)nd, nb);
}

static svam_status apply(cl_state *s, uint32_t a, uint32_t b)
{
    size_t i;
    svam_status st;
    for (i = 0; i < s->sa.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->sa, uint32_t, i);
        if (cl_tri_has(s->T + 3 * (size_t)t, b))
            s->alive[t] = 0, s->removed_tris++;
    }
    for (i = 0; i < s->chg.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->chg, uint32_t, i), nt[3];
        cl_new_tri(s, t, a, b, nt);
        memcpy(s->T + 3 * (size_t)t, nt, sizeof nt);
        if ((st = svam__clean_vlist_push(s, b, t)))
            return st;
        svam__clean_bvh_grow(s, t);
    }
    s->vlen[a] = 0;
    s->collapsed++;
    /* new candidate edges at b */
    if ((st = svam__clean_star(s, b, &s->sb)))
        return st;
    for (i = 0; i < s->sb.len; i++) {
        const uint32_t *tv = s->T + 3 * (size_t)SVAM__VEC_AT(&s->sb, uint32_t, i);
        int k;
        for (k = 0; k < 3; k++)
            if (tv[k] != b && cl_dist(cl_vx(s, b), cl_vx(s, tv[k])) < s->cand_len &&
                (st = heap_push(s, b, tv[k])))
                return st;
    }
    return SVAM_OK;
}

/* Try the collapse a -> b; *done = 1 if it was made. */
static svam_status try_collapse(cl_state *s, uint32_t a, uint32_t b, int *done)
{
    svam_status st;
    int corner = 0, nfe = 0, ok = 0;
    size_t i;
    int32_t cells[16];
    int ncells = 0, k;
    *done = 0;
    if ((s->mask[a] & ~s->mask[b]) != 0)
        return SVAM_OK;
    if (s->decimating && s->sbvh.n) {
        double l = cl_dist(cl_vx(s, a), cl_vx(s, b)), da = svam__clean_sample_dist(s, a), db = svam__clean_sample_dist(s, b);
        if (l >= s->delta && !(l <= DECIMATE_RATIO * (da < db ? da : db)))
            return SVAM_OK;
    }
    if ((st = svam__clean_star(s, a, &s->sa)) || (st = svam__clean_star(s, b, &s->sb)))
        return st;
    if ((st = classify(s, a, &s->sa, &corner, &nfe)))
        return st;
    if (corner || (nfe == 2 && !is_feature_edge(s, &s->sa, a, b)))
        return SVAM_OK;
    /* changed triangles; cells around a */
    s->chg.len = 0;
    if (++s->cur_stamp == 0) {
        memset(s->stamp, 0, s->nt * sizeof(uint32_t));
        s->cur_stamp = 1;
    }
    for (i = 0; i < s->sa.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->sa, uint32_t, i);
        s->stamp[t] = s->cur_stamp;
        if (!cl_tri_has(s->T + 3 * (size_t)t, b) && svam__vec_push(s->ctx, &s->chg, &t, 1))
            return svam__nomem(s->ctx, "clean star");
        for (k = 0; k < 2; k++) {
            int m, seen = 0;
            for (m = 0; m < ncells; m++)
                seen |= cells[m] == s->L[2 * t + k];
            if (!seen) {
                if (ncells == 16)
                    return SVAM_OK;
                cells[ncells++] = s->L[2 * t + k];
            }
        }
    }
    if (s->chg.len == s->sa.len)
        return SVAM_OK; /* ab is not an edge any more */
    for (k = 0; k < ncells; k++)
        if (!link_ok(s, a, b, cells[k]))
            return SVAM_OK;
    if (!geometry_ok(s, a, b))
        return SVAM_OK;
    if (s->decimating && s->sbvh.n && !svam__clean_clearance_ok(s, a, b))
        return SVAM_OK;
    if ((st = svam__clean_safety(s, a, b, &ok)) || !ok)
        return st;
    *done = 1;
    return apply(s, a, b);
}

/* ---- setup ---------------------------------------------------------------------------- */

static svam_status build_sites(cl_state *s, const svam_cells *cells)
{
    size_t i, n = 0;
    double *boxes;
    svam_status st;
    s->sites = cells->sites;
    s->sdist = (double *)svam__malloc_array(s->ctx, s->nv ? s->nv : 1, sizeof(double));
    s->site_idx = (uint32_t *)svam__malloc_array(s->ctx, cells->nsites + 1, sizeof(uint32_t));
    boxes = (double *)svam__malloc_array(s->ctx, cells->nsites + 1, 6 * sizeof(double));
    if (!s->sdist || !s->site_idx || !boxes) {
        svam__free(s->ctx, boxes);
        return svam__nomem(s->ctx, "clean sample boxes");
    }
    for (i = 0; i < s->nv; i++)
        s->sdist[i] = -1;
    for (i = 0; i < cells->nsites; i++)
        if (cells->site_label && cells->site_label[i] >= 0) {
            int k;
            for (k = 0; k < 3; k++)
                boxes[6 * n + k] = boxes[6 * n + k + 3] = cells->sites[3 * i + k];
            s->site_idx[n++] = (uint32_t)i;
        }
    st = svam__bvh_build(s->ctx, boxes, n, &s->sbvh);
    svam__free(s->ctx, boxes);
    return st;
}

static svam_status build_complex(cl_state *s)
{
    size_t t, nd;
    double *boxes = (double *)svam__malloc_array(s->ctx, s->nt ? s->nt : 1, 6 * sizeof(double));
    svam_status st;
    if (!boxes)
        return svam__nomem(s->ctx, "clean boxes");
    for (t = 0; t < s->nt; t++)
        cl_box_of(s, s->T + 3 * t, 3, boxes + 6 * t);
    st = svam__bvh_build(s->ctx, boxes, s->nt, &s->tbvh);
    svam__free(s->ctx, boxes);
    if (st)
        return st;
    s->tpos = (uint32_t *)svam__malloc_array(s->ctx, s->nt ? s->nt : 1, sizeof(uint32_t));
    s->tleaf = (uint32_t *)svam__malloc_array(s->ctx, s->nt ? s->nt : 1, sizeof(uint32_t));
    s->parent = (uint32_t *)svam__malloc_array(s->ctx, s->tbvh.nnodes ? s->tbvh.nnodes : 1,
                                               sizeof(uint32_t));
    if (!s->tpos || !s->tleaf || !s->parent)
        return svam__nomem(s->ctx, "clean BVH maps");
    for (nd = 0; nd < s->tbvh.nnodes; nd++)
        s->parent[nd] = SVAM_NONE;
    for (nd = 0; nd < s->tbvh.nnodes; nd++) {
        if (s->tbvh.left[nd] != SVAM_NONE) {
            s->parent[s->tbvh.left[nd]] = (uint32_t)nd;
            s->parent[s->tbvh.left[nd] + 1] = (uint32_t)nd;
        } else {
            uint32_t p;
            for (p = s->tbvh.first[nd]; p < s->tbvh.first[nd] + s->tbvh.count[nd]; p++) {
                s->tleaf[p] = (uint32_t)nd;
                s->tpos[s->tbvh.perm[p]] = p;
            }
        }
    }
    return SVAM_OK;
}

static svam_status build_adjacency(cl_state *s)
{
    size_t t;
    int k;
    svam_status st;
    s->voff = (uint32_t *)svam__calloc(s->ctx, s->nv ? s->nv : 1, sizeof(uint32_t));
    s->vlen = (uint32_t *)svam__calloc(s->ctx, s->nv ? s->nv : 1, sizeof(uint32_t));
    s->vcap = (uint32_t *)svam__calloc(s->ctx, s->nv ? s->nv : 1, sizeof(uint32_t));
    s->mask = (unsigned char *)svam__calloc(s->ctx, s->nv ? s->nv : 1, 1);
    s->alive = (unsigned char *)svam__malloc(s->ctx, s->nt ? s->nt : 1);
    s->stamp = (uint32_t *)svam__calloc(s->ctx, s->nt ? s->nt : 1, sizeof(uint32_t));
    if (!s->voff || !s->vlen || !s->vcap || !s->mask || !s->alive || !s->stamp)
        return svam__nomem(s->ctx, "clean adjacency");
    memset(s->alive, 1, s->nt);
    /* exact sizes first, then fill */
    for (t = 0; t < 3 * s->nt; t++)
        s->vcap[s->T[t]]++;
    for (t = 0; t < s->nv; t++) {
        s->voff[t] = (uint32_t)s->pool.len;
        if ((st = svam__vec_push(s->ctx, &s->pool, NULL, s->vcap[t])))
            return svam__nomem(s->ctx, "clean adjacency");
    }
    for (t = 0; t < s->nt; t++)
        for (k = 0; k < 3; k++)
            if ((st = svam__clean_vlist_push(s, s->T[3 * t + k], (uint32_t)t)))
                return st;
    return SVAM_OK;
}

static void set_masks(cl_state *s, const double box[6])
{
    size_t v;
    int k;
    for (v = 0; v < s->nv; v++)
        for (k = 0; k < 6; k++)
            if (s->V[3 * v + k % 3] == box[k])
                s->mask[v] |= (unsigned char)(1u << k);
}

/* Push every current edge shorter than delta (each from its lower-numbered triangle
 * side; duplicates are harmless). */
static svam_status push_short_edges(cl_state *s)
{
    size_t t;
    int k;
    svam_status st;
    for (t = 0; t < s->nt; t++) {
        if (!s->alive[t])
            continue;
        for (k = 0; k < 3; k++) {
            uint32_t u = s->T[3 * t + k], v = s->T[3 * t + (k + 1) % 3];
            if (u < v && cl_dist(cl_vx(s, u), cl_vx(s, v)) < s->cand_len && (st = heap_push(s, u, v)))
                return st;
            if (u > v && cl_dist(cl_vx(s, u), cl_vx(s, v)) < s->cand_len && (st = heap_push(s, v, u)))
                return st;
        }
    }
    return SVAM_OK;
}

/* Push the shortest edge of every needle: a triangle whose smallest angle is below
 * NEEDLE_DEG, when that edge is shorter than the spacing. */
static svam_status push_needle_edges(cl_state *s)
{
    size_t t;
    svam_status st;
    double lim = cos(NEEDLE_DEG * 3.14159265358979323846 / 180.0);
    for (t = 0; t < s->nt; t++) {
        const uint32_t *tv = s->T + 3 * t;
        int k;
        if (!s->alive[t] || !(svam__clean_max_cos(cl_vx(s, tv[0]), cl_vx(s, tv[1]), cl_vx(s, tv[2])) > lim))
            continue;
        for (k = 0; k < 3; k++)
            if (cl_dist(cl_vx(s, tv[k]), cl_vx(s, tv[(k + 1) % 3])) < s->needle_len &&
                (st = heap_push(s, tv[k], tv[(k + 1) % 3])))
                return st;
    }
    return SVAM_OK;
}

/* mode 0: edges shorter than delta; 1: needle edges; 2: decimation of flat regions
 * (every edge, tight normal bound) */
static svam_status run_passes(cl_state *s, int mode)
{
    int pass, needles = mode == 1;
    svam_status st;
    s->cand_len = mode == 2 ? HUGE_VAL : s->delta;
    s->cos_cur = mode == 2 ? s->cos_flat : s->cos_turn;
    s->decimating = mode == 2;
    if (mode == 2 && !(s->cos_flat <= 1))
        return SVAM_OK;
    for (pass = 0; pass < CLEAN_MAX_PASSES; pass++) {
        size_t before = s->collapsed;
        s->heap.len = 0;
        if ((st = needles ? push_needle_edges(s) : push_short_edges(s)))
            return st;
        while (s->heap.len) {
            heap_item it = heap_pop(s);
            int done = 0;
            uint32_t a = it.v, b = it.u;
            if (s->vlen[it.u] == 0 || s->vlen[it.v] == 0)
                continue;
            /* move the vertex on fewer box planes; otherwise the later-numbered one */
            if (cl_popcount6(s->mask[it.v]) > cl_popcount6(s->mask[it.u]))
                a = it.u, b = it.v;
            if ((st = try_collapse(s, a, b, &done)))
                return st;
            if (!done && (st = try_collapse(s, b, a, &done)))
                return st;
            if ((s->collapsed & 1023u) == 0 && done &&
                (st = svam__progress(s->ctx, "clean", 0.0)))
                return st;
        }
        if (s->collapsed == before)
            break;
    }
    return SVAM_OK;
}

static void state_free(cl_state *s)
{
    svam_ctx *ctx = s->ctx;
    svam__free(ctx, s->alive), svam__free(ctx, s->mask), svam__free(ctx, s->voff);
    svam__free(ctx, s->vlen), svam__free(ctx, s->vcap), svam__free(ctx, s->stamp);
    svam__free(ctx, s->tpos);
    svam__free(ctx, s->tleaf), svam__free(ctx, s->parent);
    svam__comp_tris_free(ctx, &s->ctris);
    svam__bvh_free(ctx, &s->tbvh), svam__bvh_free(ctx, &s->sbvh);
    svam__free(ctx, s->sdist), svam__free(ctx, s->site_idx);
    svam__vec_free(ctx, &s->pool), svam__vec_free(ctx, &s->heap);
    svam__vec_free(ctx, &s->sa), svam__vec_free(ctx, &s->sb);
    svam__vec_free(ctx, &s->chg), svam__vec_free(ctx, &s->nbr);
}

/* ---- public ---------------------------------------------------------------------------- */

void svam_cells_clean_options_init(svam_cells_clean_options *o)
{
    memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
}

static svam_status check_args(svam_ctx *ctx, const svam_cells *cells,
                              const svam_mesh *components, size_t ncomp,
                              const svam_cells_clean_options *opt, svam_cells_clean_options *o)
{
    size_t t;
    svam_cells_clean_options_init(o);
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_cells_clean_options"))
        return SVAM_E_INVALID_ARG;
    if (opt)
        *o = *opt;
    if (!cells || (ncomp && !components))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "clean: NULL argument");
    if (ncomp != cells->ncomp)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "clean: %lu components given for %lu cells", (unsigned long)ncomp,
                          (unsigned long)cells->ncomp);
    if (!(o->min_edge >= 0) || !(o->max_normal_turn_deg >= 0 && o->max_normal_turn_deg < 180) ||
        !(o->decimate_turn_deg < 180))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "clean: bad min_edge or max_normal_turn_deg");
    if (cells->nv > UINT32_MAX || cells->nt > UINT32_MAX / 4)
        return svam__fail(ctx, SVAM_E_LIMIT, "clean: complex too large");
    for (t = 0; t < 3 * cells->nt; t++)
        if (cells->T[t] >= cells->nv)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "clean: triangle %lu has a vertex out of range",
                              (unsigned long)(t / 3));
    return SVAM_OK;
}

svam_status svam_cells_clean(svam_ctx *ctx, svam_cells *cells, const svam_mesh *components,
                             size_t ncomp, const svam_cells_clean_options *opt,
                             svam_cells_clean_report *rep)
{
    svam_cells_clean_options o;
    cl_state s;
    cl_out out;
    svam_status st;
    double before_min = 0, after_min = 0;
    size_t nshort = 0, nv0;
    if (rep) {
        memset(rep, 0, sizeof *rep);
        rep->struct_size = sizeof *rep;
    }
    if ((st = check_args(ctx, cells, components, ncomp, opt, &o)))
        return st;
    memset(&s, 0, sizeof s);
    memset(&out, 0, sizeof out);
    s.ctx = ctx, s.nv = cells->nv, s.nt = cells->nt, s.V = cells->V, s.L = cells->label;
    s.comp = components;
    s.delta = o.min_edge > 0 ? o.min_edge : 0.2 * cells->spacing;
    s.cos_turn = cos((o.max_normal_turn_deg > 0 ? o.max_normal_turn_deg : 30.0) * 3.14159265358979323846 / 180.0);
    s.cos_flip = s.cos_turn;
    s.cos_flat = o.decimate_turn_deg < 0 ? 2.0 /* off */
                 : cos((o.decimate_turn_deg > 0 ? o.decimate_turn_deg : 10.0) * 3.14159265358979323846 / 180.0);
    s.needle_len = cells->spacing > s.delta ? cells->spacing : s.delta;
    svam__vec_init(&s.pool, sizeof(uint32_t)), svam__vec_init(&s.heap, sizeof(heap_item));
    svam__vec_init(&s.sa, sizeof(uint32_t)), svam__vec_init(&s.sb, sizeof(uint32_t));
    svam__vec_init(&s.chg, sizeof(uint32_t)), svam__vec_init(&s.nbr, sizeof(uint32_t));
    s.T = (uint32_t *)svam__malloc_array(ctx, cells->nt ? cells->nt : 1, 3 * sizeof(uint32_t));
    if (!s.T)
        return svam__nomem(ctx, "clean triangles");
    memcpy(s.T, cells->T, cells->nt * 3 * sizeof(uint32_t));
    st = svam__clean_edge_stats(ctx, cells->V, cells->T, cells->nt, s.delta, &before_min, &nshort);
    if (!st)
        st = build_adjacency(&s);
    if (!st)
        set_masks(&s, cells->box), st = svam__comp_tris_build(ctx, components, ncomp, &s.ctris);
    if (!st)
        st = build_complex(&s);
    if (!st && cells->sites && cells->nsites)
        st = build_sites(&s, cells);
    if (!st)
        st = run_passes(&s, 0);
    if (!st)
        st = svam__clean_flip_passes(&s);
    if (!st)
        st = run_passes(&s, 1);
    if (!st)
        st = svam__clean_flip_passes(&s);
    if (!st)
        st = run_passes(&s, 2);
    if (!st)
        st = svam__clean_flip_passes(&s);
    if (!st)
        st = run_passes(&s, 0);
    if (!st)
        st = svam__clean_compact(&s, ncomp, &out);
    if (!st)
        st = svam__clean_edge_stats(ctx, out.V, out.T, out.nt, s.delta, &after_min, &nshort);
    state_free(&s);
    svam__free(ctx, s.T);
    if (st) {
        svam__clean_out_free(ctx, &out);
        return st;
    }
    nv0 = cells->nv;
    svam__free(ctx, cells->V), svam__free(ctx, cells->T), svam__free(ctx, cells->label);
    svam__free(ctx, cells->cell_first), svam__free(ctx, cells->cell_tris);
    svam__free(ctx, cells->cell_flip), svam__free(ctx, cells->cell_volume);
    cells->V = out.V, cells->T = out.T, cells->label = out.label;
    cells->cell_first = out.cell_first, cells->cell_tris = out.cell_tris;
    cells->cell_flip = out.cell_flip, cells->cell_volume = out.cell_volume;
    if (rep) {
        rep->collapsed_edges = s.collapsed;
        rep->removed_triangles = cells->nt - out.nt;
        rep->removed_vertices = nv0 - out.nv;
        rep->min_edge_before = before_min;
        rep->min_edge_after = after_min;
        rep->short_edges_left = nshort;
        rep->flipped_edges = s.flipped;
    }
    cells->nv = out.nv, cells->nt = out.nt;
    return SVAM_OK;
}

