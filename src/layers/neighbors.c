/* layers/neighbors.c — face adjacency of a tetrahedral mesh.
 * Based on: bucketing faces by their smallest vertex with a counting sort of the tets
 * (a tet's four faces have only two distinct smallest vertices, so each tet is entered
 * in two buckets), then matching the faces of one bucket in a small open-addressing
 * table keyed by the face's two other vertices. Every pass streams or stays near the
 * vertex being processed, which is what makes it fast on spatially ordered meshes. */
#include "layers/internal.h"

/* One face in the matching table. stamp says which bucket wrote it: slots left by
 * earlier buckets are free without clearing the table. */
typedef struct face_slot {
    uint32_t b, c;      /* the face's two larger vertices, b < c */
    uint32_t f;         /* 4·tet + local face */
    uint32_t stamp;     /* 1 + the bucket's rank; 0 = never used */
} face_slot;

typedef struct matcher {
    svam_ctx *ctx;
    const uint32_t *T;
    uint32_t *nb;
    face_slot *slot;
    uint32_t mask, shift, stamp;
} matcher;

/* Local indices of the smallest (*p1) and second smallest (*p2) vertex of tet q. */
static void two_smallest(const uint32_t *q, int *p1, int *p2)
{
    int a = q[0] < q[1] ? 0 : 1, b = 1 - a, c = q[2] < q[3] ? 2 : 3, d = 5 - c;
    if (q[a] < q[c]) {
        *p1 = a;
        *p2 = q[b] < q[c] ? b : c;
    } else {
        *p1 = c;
        *p2 = q[d] < q[a] ? d : a;
    }
}

/* Thread the two entries of every tet into the lists of its smallest and second smallest
 * vertex, checking the input on the way. An entry is 4·t + (local index of the list's
 * vertex), stored plus one (0 ends a list). The links live in nb itself, in slots whose
 * final value is only written after the entry has been passed: the entry of the
 * smallest vertex (local p1) links through slot (p1 + 1) & 3, a face containing that
 * vertex, matched in its own bucket; the other entry links through slot p1, the face
 * opposite the smallest vertex, matched later in the second vertex's bucket.
 * head[2v] = first entry of v's list, head[2v + 1] = its length. */
static svam_status thread_lists(svam_ctx *ctx, const svam_tetmesh *m, uint32_t *head, uint32_t *nb,
                                uint32_t *longest)
{
    size_t t;
    uint32_t big = 0;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *q = m->T + 4 * t;
        uint32_t *h, e = (uint32_t)(4 * t);
        int p1, p2, j;
        for (j = 0; j < 4; j++)
            if (q[j] >= m->nv)
                return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: tet %zu uses vertex %u, only "
                                  "%zu vertices", t, q[j], m->nv);
        if (q[0] == q[1] || q[0] == q[2] || q[0] == q[3] || q[1] == q[2] || q[1] == q[3] ||
            q[2] == q[3])
            return svam__fail(ctx, SVAM_E_BAD_MESH, "layers: tet %zu repeats a vertex", t);
        two_smallest(q, &p1, &p2);
        h = head + 2 * (size_t)q[p1];
        nb[e + (((uint32_t)p1 + 1) & 3u)] = h[0];
        h[0] = e + (uint32_t)p1 + 1;
        big = ++h[1] > big ? h[1] : big;
        h = head + 2 * (size_t)q[p2];
        nb[e + (uint32_t)p1] = h[0];
        h[0] = e + (uint32_t)p2 + 1;
        big = ++h[1] > big ? h[1] : big;
    }
    *longest = big;
    return SVAM_OK;
}

/* Enter face f (vertices a < b < c, a the bucket's vertex) and pair it with its twin. */
static svam_status add_face(matcher *x, uint32_t a, uint32_t b, uint32_t c, uint32_t f)
{
    uint32_t h = (b * 0x9E3779B1u + c * 0x85EBCA77u) >> x->shift;
    for (;; h = (h + 1) & x->mask) {
        face_slot *s = x->slot + h;
        if (s->stamp != x->stamp) {
            s->b = b, s->c = c, s->f = f, s->stamp = x->stamp;
            return SVAM_OK;
        }
        if (s->b != b || s->c != c)
            continue;
        if (x->nb[s->f] != SVAM_LAYERS_NO_TET)
            return svam__fail(x->ctx, SVAM_E_BAD_MESH, "layers: face (%u, %u, %u) is shared by "
                              "more than two tets (tets %u, %u and %u)", a, b, c, s->f / 4,
                              x->nb[s->f], f / 4);
        x->nb[s->f] = f / 4;
        x->nb[f] = s->f / 4;
        return SVAM_OK;
    }
}

/* The faces of tet t (entry e = 4t + p) whose smallest vertex is a = T[e]: the three
 * containing a when a is the tet's smallest vertex, else the one not containing the
 * smaller vertex. Their slots start as "no neighbour"; *next gets the list's next
 * entry first, since one of those slots holds it. */
static svam_status add_entry(matcher *x, uint32_t e, uint32_t *next)
{
    uint32_t t4 = e & ~3u, p = e & 3u, a, o[3];
    const uint32_t *q = x->T + t4;
    int i, below = -1;
    svam_status st = SVAM_OK;
    a = q[p];
    for (i = 0; i < 3; i++) {
        o[i] = (p + 1 + (uint32_t)i) & 3u;
        if (q[o[i]] < a)
            below = (int)o[i];
    }
    if (below >= 0) {
        uint32_t u = q[o[0]], w = q[o[1]];
        *next = x->nb[t4 + (uint32_t)below];
        x->nb[t4 + (uint32_t)below] = SVAM_LAYERS_NO_TET;
        for (i = 0; i < 3; i++) /* the two vertices other than a and the smaller one */
            if (o[i] == (uint32_t)below) {
                u = q[o[(i + 1) % 3]];
                w = q[o[(i + 2) % 3]];
            }
        return u < w ? add_face(x, a, u, w, t4 + (uint32_t)below)
                     : add_face(x, a, w, u, t4 + (uint32_t)below);
    }
    *next = x->nb[t4 + o[0]];
    for (i = 0; i < 3; i++)
        x->nb[t4 + o[i]] = SVAM_LAYERS_NO_TET;
    for (i = 0; i < 3 && !st; i++) {
        uint32_t u = q[o[(i + 1) % 3]], w = q[o[(i + 2) % 3]];
        st = u < w ? add_face(x, a, u, w, t4 + o[i]) : add_face(x, a, w, u, t4 + o[i]);
    }
    return st;
}

/* Table size for a bucket of n entries (at most 3n faces): a power of two >= 4n, so
 * the load stays at or below 3/4. */
static uint32_t table_bits(uint32_t n)
{
    uint32_t bits = 3;
    while (((uint64_t)1 << bits) < 4 * (uint64_t)n)
        bits++;
    return bits;
}

static svam_status match_buckets(matcher *x, const uint32_t *head, size_t nv)
{
    size_t v;
    svam_status st = SVAM_OK;
    for (v = 0; v < nv && !st; v++) {
        uint32_t bits, e = head[2 * v];
        if (!e)
            continue;
        bits = table_bits(head[2 * v + 1]);
        x->mask = (uint32_t)(((uint64_t)1 << bits) - 1);
        x->shift = 32 - bits;
        x->stamp++;
        while (e && !st)
            st = add_entry(x, e - 1, &e);
    }
    return st;
}

svam_status svam_layers_tet_neighbors(svam_ctx *ctx, const svam_tetmesh *m, uint32_t **neighbors)
{
    uint32_t *head = NULL, longest = 0;
    matcher x;
    svam_status st;
    *neighbors = NULL;
    if (!m || (m->nt && !m->T))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: NULL tet mesh");
    if (m->nt > UINT32_MAX / 4)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: %zu tets exceed 32-bit face ids",
                          m->nt);
    memset(&x, 0, sizeof x);
    x.ctx = ctx;
    x.T = m->T;
    head = (uint32_t *)svam__calloc(ctx, m->nv, 2 * sizeof *head);
    x.nb = (uint32_t *)svam__malloc_array(ctx, m->nt, 4 * sizeof *x.nb);
    if (!head || !x.nb) {
        st = svam__nomem(ctx, "tet neighbours");
        goto done;
    }
    st = thread_lists(ctx, m, head, x.nb, &longest);
    if (st)
        goto done;
    x.slot = (face_slot *)svam__calloc(ctx, (size_t)1 << table_bits(longest), sizeof *x.slot);
    if (!x.slot) {
        st = svam__nomem(ctx, "tet neighbours");
        goto done;
    }
    st = match_buckets(&x, head, m->nv);
done:
    svam__free(ctx, head);
    svam__free(ctx, x.slot);
    if (st) {
        svam__free(ctx, x.nb);
        return st;
    }
    *neighbors = x.nb;
    return SVAM_OK;
}

void svam_layers_neighbors_free(svam_ctx *ctx, uint32_t *neighbors)
{
    svam__free(ctx, neighbors);
}
