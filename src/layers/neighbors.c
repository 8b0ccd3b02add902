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

/* Bucket sizes (start[v + 1] = entries of vertex v) and the input checks. */
static svam_status count_buckets(svam_ctx *ctx, const svam_tetmesh *m, uint32_t *start)
{
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *q = m->T + 4 * t;
        int p1, p2, j;
        for (j = 0; j < 4; j++)
            if (q[j] >= m->nv)
                return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: tet %zu uses vertex %u, only "
                                  "%zu vertices", t, q[j], m->nv);
        if (q[0] == q[1] || q[0] == q[2] || q[0] == q[3] || q[1] == q[2] || q[1] == q[3] ||
            q[2] == q[3])
            return svam__fail(ctx, SVAM_E_BAD_MESH, "layers: tet %zu repeats a vertex", t);
        two_smallest(q, &p1, &p2);
        start[q[p1] + 1]++;
        start[q[p2] + 1]++;
    }
    return SVAM_OK;
}

/* ent[start[v]..start[v+1]) = 4·t + (local index of v in t) for the tets whose faces
 * have v as smallest vertex; start[] is advanced to the ends and shifted back. */
static void fill_buckets(const svam_tetmesh *m, uint32_t *start, uint32_t *ent)
{
    size_t t, v;
    for (v = 0; v < m->nv; v++)
        start[v + 1] += start[v];
    for (t = 0; t < m->nt; t++) {
        const uint32_t *q = m->T + 4 * t;
        int p1, p2;
        two_smallest(q, &p1, &p2);
        ent[start[q[p1]]++] = (uint32_t)(4 * t) + (uint32_t)p1;
        ent[start[q[p2]]++] = (uint32_t)(4 * t) + (uint32_t)p2;
    }
    for (v = m->nv; v > 0; v--)
        start[v] = start[v - 1];
    start[0] = 0;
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
 * smaller vertex. */
static svam_status add_entry(matcher *x, uint32_t e)
{
    const uint32_t *q = x->T + (e & ~3u);
    uint32_t p = e & 3u, a = q[p], o[3];
    int i, k = 0, below = -1;
    svam_status st = SVAM_OK;
    for (i = 1; i < 4; i++) {
        uint32_t j = (p + (uint32_t)i) & 3u;
        o[k++] = j;
        if (q[j] < a)
            below = (int)j;
    }
    for (i = 0; i < 3 && !st; i++) {
        uint32_t face = o[i], u, w;
        if (below >= 0 && face != (uint32_t)below)
            continue;
        u = q[o[(i + 1) % 3]];
        w = q[o[(i + 2) % 3]];
        st = u < w ? add_face(x, a, u, w, (e & ~3u) + face) : add_face(x, a, w, u, (e & ~3u) + face);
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

static svam_status match_buckets(matcher *x, const uint32_t *start, const uint32_t *ent, size_t nv)
{
    size_t v;
    uint32_t i;
    svam_status st = SVAM_OK;
    for (v = 0; v < nv && !st; v++) {
        uint32_t bits;
        if (start[v + 1] == start[v])
            continue;
        bits = table_bits(start[v + 1] - start[v]);
        x->mask = (uint32_t)(((uint64_t)1 << bits) - 1);
        x->shift = 32 - bits;
        x->stamp++;
        for (i = start[v]; i < start[v + 1] && !st; i++)
            st = add_entry(x, ent[i]);
    }
    return st;
}

static uint32_t largest_bucket(const uint32_t *start, size_t nv)
{
    uint32_t big = 0;
    size_t v;
    for (v = 0; v < nv; v++)
        big = start[v + 1] - start[v] > big ? start[v + 1] - start[v] : big;
    return big;
}

svam_status svam_layers_tet_neighbors(svam_ctx *ctx, const svam_tetmesh *m, uint32_t **neighbors)
{
    size_t nf, i;
    uint32_t *start = NULL, *ent = NULL;
    matcher x;
    svam_status st;
    *neighbors = NULL;
    if (!m || (m->nt && !m->T))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: NULL tet mesh");
    if (m->nt > UINT32_MAX / 4)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: %zu tets exceed 32-bit face ids",
                          m->nt);
    nf = 4 * m->nt;
    memset(&x, 0, sizeof x);
    x.ctx = ctx;
    x.T = m->T;
    start = (uint32_t *)svam__calloc(ctx, m->nv + 1, sizeof *start);
    ent = (uint32_t *)svam__malloc_array(ctx, 2 * m->nt, sizeof *ent);
    x.nb = (uint32_t *)svam__malloc_array(ctx, nf, sizeof *x.nb);
    if (!start || !ent || !x.nb) {
        st = svam__nomem(ctx, "tet neighbours");
        goto done;
    }
    st = count_buckets(ctx, m, start);
    if (st)
        goto done;
    fill_buckets(m, start, ent);
    x.slot = (face_slot *)svam__calloc(ctx, (size_t)1 << table_bits(largest_bucket(start, m->nv)),
                                       sizeof *x.slot);
    if (!x.slot) {
        st = svam__nomem(ctx, "tet neighbours");
        goto done;
    }
    for (i = 0; i < nf; i++)
        x.nb[i] = SVAM_LAYERS_NO_TET;
    st = match_buckets(&x, start, ent, m->nv);
done:
    svam__free(ctx, start);
    svam__free(ctx, ent);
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
