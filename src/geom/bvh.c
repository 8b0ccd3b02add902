/* geom/bvh.c — bounding-volume hierarchy over axis-aligned boxes: box queries, all
 * overlapping pairs of one tree (self) or two trees.
 * Based on: linear BVH over the Morton order of the box centres (Lauterbach et al.,
 * "Fast BVH construction on GPUs", 2009), split at the middle of each range; simultaneous
 * descent of two trees for pair queries (Ericson, "Real-Time Collision Detection", 2005,
 * ch. 6). */
#include "internal.h"

#define LEAF_SIZE 4

typedef struct build_state {
    svam__bvh *b;
    size_t next; /* next free node */
} build_state;

static int box_overlap(const double *a, const double *b)
{
    return a[0] <= b[3] && b[0] <= a[3] && a[1] <= b[4] && b[1] <= a[4] && a[2] <= b[5] &&
           b[2] <= a[5];
}

/* Morton code of the box centre quantised on a 2^21 grid over the centres' bounds */
static uint64_t morton(const double *box, const double *lo, const double *scale)
{
    uint64_t code = 0;
    int k;
    for (k = 0; k < 3; k++) {
        double c = 0.5 * box[k] + 0.5 * box[k + 3];
        double q = (c - lo[k]) * scale[k];
        uint64_t u = q <= 0 ? 0 : q >= 2097151.0 ? 2097151u : (uint64_t)q;
        code |= svam__spread3(u) << k;
    }
    return code;
}

/* Recursion depth is about log2(n / LEAF_SIZE): every range is halved. */
static void build_node(build_state *s, size_t node, size_t first, size_t count)
{
    svam__bvh *b = s->b;
    double *nb = b->nbox + 6 * node;
    if (count <= LEAF_SIZE) {
        size_t i;
        b->left[node] = SVAM_NONE;
        b->first[node] = (uint32_t)first;
        b->count[node] = (uint32_t)count;
        memcpy(nb, b->box + 6 * first, 6 * sizeof *nb);
        for (i = first + 1; i < first + count; i++)
            svam__box_grow(nb, b->box + 6 * i);
    } else {
        size_t half = count / 2, l = s->next;
        s->next += 2;
        b->left[node] = (uint32_t)l;
        b->first[node] = (uint32_t)first;
        b->count[node] = 0;
        build_node(s, l, first, half);
        build_node(s, l + 1, first + half, count - half);
        memcpy(nb, b->nbox + 6 * l, 6 * sizeof *nb);
        svam__box_grow(nb, b->nbox + 6 * (l + 1));
    }
}

/* Order the boxes along the Morton curve of their centres (ties by index). */
static svam_status morton_order(svam_ctx *ctx, const double *boxes, size_t n, uint32_t *perm)
{
    double lo[3], hi[3], scale[3];
    uint64_t *code = (uint64_t *)svam__malloc_array(ctx, n, sizeof *code);
    size_t i;
    int k;
    svam_status st;
    if (!code)
        return svam__nomem(ctx, "BVH");
    for (k = 0; k < 3; k++)
        lo[k] = hi[k] = 0.5 * boxes[k] + 0.5 * boxes[k + 3];
    for (i = 1; i < n; i++)
        for (k = 0; k < 3; k++) {
            double c = 0.5 * boxes[6 * i + (size_t)k] + 0.5 * boxes[6 * i + 3 + (size_t)k];
            if (c < lo[k])
                lo[k] = c;
            if (c > hi[k])
                hi[k] = c;
        }
    for (k = 0; k < 3; k++)
        scale[k] = hi[k] > lo[k] ? 2097151.0 / (hi[k] - lo[k]) : 0.0;
    for (i = 0; i < n; i++) {
        perm[i] = (uint32_t)i;
        code[i] = morton(boxes + 6 * i, lo, scale);
    }
    st = svam__radix_sort_u64(ctx, code, perm, n);
    svam__free(ctx, code);
    return st;
}

void svam__bvh_free(svam_ctx *ctx, svam__bvh *b)
{
    svam__free(ctx, b->nbox);
    svam__free(ctx, b->left);
    svam__free(ctx, b->first);
    svam__free(ctx, b->count);
    svam__free(ctx, b->perm);
    svam__free(ctx, b->box);
    memset(b, 0, sizeof *b);
}

svam_status svam__bvh_build(svam_ctx *ctx, const double *boxes, size_t n, svam__bvh *out)
{
    build_state s;
    size_t i, maxnodes = n ? 2 * n : 1;
    svam_status st;
    memset(out, 0, sizeof *out);
    if (n >= (size_t)UINT32_MAX / 2)
        return svam__fail(ctx, SVAM_E_LIMIT, "too many boxes for the BVH (%zu)", n);
    out->n = n;
    out->nbox = (double *)svam__malloc_array(ctx, maxnodes, 6 * sizeof(double));
    out->left = (uint32_t *)svam__malloc_array(ctx, maxnodes, sizeof(uint32_t));
    out->first = (uint32_t *)svam__malloc_array(ctx, maxnodes, sizeof(uint32_t));
    out->count = (uint32_t *)svam__malloc_array(ctx, maxnodes, sizeof(uint32_t));
    out->perm = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    out->box = (double *)svam__malloc_array(ctx, n, 6 * sizeof(double));
    if (!out->nbox || !out->left || !out->first || !out->count || !out->perm || !out->box) {
        svam__bvh_free(ctx, out);
        return svam__nomem(ctx, "BVH");
    }
    if (n == 0)
        return SVAM_OK;
    st = morton_order(ctx, boxes, n, out->perm);
    if (st != SVAM_OK) {
        svam__bvh_free(ctx, out);
        return st;
    }
    for (i = 0; i < n; i++) /* leaf order keeps the traversal's memory access local */
        memcpy(out->box + 6 * i, boxes + 6 * (size_t)out->perm[i], 6 * sizeof(double));
    s.b = out;
    s.next = 1;
    build_node(&s, 0, 0, n);
    out->nnodes = s.next;
    return SVAM_OK;
}

/* ---- traversal ---------------------------------------------------------------------- */

typedef struct node_pair {
    uint32_t a, b;
} node_pair;

/* Nodes the query's stack can hold. Every range is halved, so a tree of fewer than 2^32
 * boxes is at most 32 levels deep and the stack holds at most one node per level plus
 * two: no allocation, and so no failure, in the innermost loops of its callers. */
#define QUERY_STACK 128

svam_status svam__bvh_query(svam_ctx *ctx, const svam__bvh *b, const double q[6],
                            svam__bvh_hit_fn fn, void *user)
{
    uint32_t stack[QUERY_STACK];
    size_t n = 0;
    svam_status st = SVAM_OK;
    if (b->nnodes == 0)
        return SVAM_OK;
    stack[n++] = 0;
    while (st == SVAM_OK && n > 0) {
        uint32_t nd = stack[--n];
        if (!box_overlap(b->nbox + 6 * (size_t)nd, q))
            continue;
        if (b->left[nd] == SVAM_NONE) {
            uint32_t i;
            for (i = b->first[nd]; i < b->first[nd] + b->count[nd] && st == SVAM_OK; i++)
                if (box_overlap(b->box + 6 * (size_t)i, q))
                    st = fn(user, b->perm[i]);
        } else if (n + 2 <= QUERY_STACK) {
            stack[n++] = b->left[nd] + 1;
            stack[n++] = b->left[nd];
        } else {
            return svam__fail(ctx, SVAM_E_INTERNAL, "BVH deeper than its build allows");
        }
    }
    return st;
}

static svam_status leaf_pairs(const svam__bvh *a, uint32_t na, const svam__bvh *b, uint32_t nb,
                              int self, svam__bvh_pair_fn fn, void *user)
{
    uint32_t i, j;
    svam_status st = SVAM_OK;
    for (i = a->first[na]; i < a->first[na] + a->count[na]; i++) {
        uint32_t j0 = self && na == nb ? i + 1 : b->first[nb];
        const double *bi = a->box + 6 * (size_t)i;
        for (j = j0; j < b->first[nb] + b->count[nb]; j++) {
            uint32_t x = a->perm[i], y = b->perm[j];
            if (!box_overlap(bi, b->box + 6 * (size_t)j))
                continue;
            if (self && y < x) {
                uint32_t t = x;
                x = y;
                y = t;
            }
            st = fn(user, x, y);
            if (st != SVAM_OK)
                return st;
        }
    }
    return SVAM_OK;
}

/* Simultaneous descent. In self mode a pair (n, n) stands for "all pairs inside n". */
static svam_status descend(svam_ctx *ctx, const svam__bvh *a, const svam__bvh *b, int self,
                           svam__bvh_pair_fn fn, void *user)
{
    svam__vec stack;
    node_pair p;
    svam_status st;
    if (a->nnodes == 0 || b->nnodes == 0)
        return SVAM_OK;
    svam__vec_init(&stack, sizeof(node_pair));
    p.a = p.b = 0;
    st = svam__vec_push(ctx, &stack, &p, 1);
    while (st == SVAM_OK && stack.len > 0) {
        node_pair q[3];
        size_t nq = 0;
        int la, lb;
        p = SVAM__VEC_AT(&stack, node_pair, --stack.len);
        la = a->left[p.a] == SVAM_NONE;
        lb = b->left[p.b] == SVAM_NONE;
        if (self && p.a == p.b) {
            if (la) {
                st = leaf_pairs(a, p.a, b, p.b, 1, fn, user);
                continue;
            }
            q[0].a = q[0].b = a->left[p.a];
            q[1].a = q[1].b = a->left[p.a] + 1;
            q[2].a = a->left[p.a];
            q[2].b = a->left[p.a] + 1;
            nq = 3;
        } else {
            if (!box_overlap(a->nbox + 6 * (size_t)p.a, b->nbox + 6 * (size_t)p.b))
                continue;
            if (la && lb) {
                st = leaf_pairs(a, p.a, b, p.b, self, fn, user);
                continue;
            }
            /* split the node that is not a leaf (the one with more boxes when both can) */
            if (lb || (!la && a->nbox[6 * (size_t)p.a + 3] - a->nbox[6 * (size_t)p.a] >=
                                  b->nbox[6 * (size_t)p.b + 3] - b->nbox[6 * (size_t)p.b])) {
                q[0].a = a->left[p.a], q[0].b = p.b;
                q[1].a = a->left[p.a] + 1, q[1].b = p.b;
            } else {
                q[0].a = p.a, q[0].b = b->left[p.b];
                q[1].a = p.a, q[1].b = b->left[p.b] + 1;
            }
            nq = 2;
        }
        st = svam__vec_push(ctx, &stack, q, nq);
    }
    svam__vec_free(ctx, &stack);
    return st;
}

svam_status svam__bvh_self_pairs(svam_ctx *ctx, const svam__bvh *b, svam__bvh_pair_fn fn,
                                 void *user)
{
    return descend(ctx, b, b, 1, fn, user);
}

svam_status svam__bvh_pairs(svam_ctx *ctx, const svam__bvh *a, const svam__bvh *b,
                            svam__bvh_pair_fn fn, void *user)
{
    return descend(ctx, a, b, 0, fn, user);
}
