/* layers/neighbors.c — face adjacency of a tetrahedral mesh.
 * Based on: bucketing faces by their smallest vertex (a counting sort), then matching
 * the remaining vertex pairs inside each small bucket. */
#include "layers/internal.h"
#include <stdlib.h>

typedef struct face_rec {
    uint64_t key;    /* the two larger vertex ids of the face: b·2^32 + c */
    uint32_t f;      /* 4·tet + local face */
} face_rec;

static int face_cmp(const void *pa, const void *pb)
{
    const face_rec *x = (const face_rec *)pa, *y = (const face_rec *)pb;
    if (x->key != y->key)
        return x->key < y->key ? -1 : 1;
    return x->f < y->f ? -1 : (x->f > y->f);
}

static int face_less(const face_rec *x, const face_rec *y)
{
    return x->key < y->key || (x->key == y->key && x->f < y->f);
}

static void sort_bucket(face_rec *r, size_t n)
{
    size_t i, j;
    if (n > 24) {
        qsort(r, n, sizeof *r, face_cmp);
        return;
    }
    for (i = 1; i < n; i++) {
        face_rec v = r[i];
        for (j = i; j > 0 && face_less(&v, &r[j - 1]); j--)
            r[j] = r[j - 1];
        r[j] = v;
    }
}

static void face_sorted(const uint32_t *q, int i, uint32_t s[3])
{
    uint32_t a = q[(i + 1) & 3], b = q[(i + 2) & 3], c = q[(i + 3) & 3], t;
    if (a > b) { t = a; a = b; b = t; }
    if (b > c) { t = b; b = c; c = t; }
    if (a > b) { t = a; a = b; b = t; }
    s[0] = a;
    s[1] = b;
    s[2] = c;
}

static svam_status match_bucket(svam_ctx *ctx, face_rec *r, size_t n, uint32_t a, uint32_t *nb)
{
    size_t i = 0;
    sort_bucket(r, n);
    while (i < n) {
        size_t j = i + 1;
        while (j < n && r[j].key == r[i].key)
            j++;
        if (j - i > 2)
            return svam__fail(ctx, SVAM_E_BAD_MESH, "layers: face (%u, %u, %u) is shared by %zu "
                              "tets (first: tets %u and %u)", a, (uint32_t)(r[i].key >> 32),
                              (uint32_t)r[i].key, j - i, r[i].f / 4, r[i + 1].f / 4);
        if (j - i == 2) {
            nb[r[i].f] = r[i + 1].f / 4;
            nb[r[i + 1].f] = r[i].f / 4;
        }
        i = j;
    }
    return SVAM_OK;
}

/* start[v + 1] = number of faces whose smallest vertex is v. Three faces of a tet contain
 * its smallest vertex; the fourth starts at the second smallest. */
static svam_status count_buckets(svam_ctx *ctx, const svam_tetmesh *m, size_t *start)
{
    size_t i;
    for (i = 0; i < m->nt; i++) {
        const uint32_t *q = m->T + 4 * i;
        uint32_t m1 = UINT32_MAX, m2 = UINT32_MAX;
        int j;
        for (j = 0; j < 4; j++) {
            if (q[j] < m1) {
                m2 = m1;
                m1 = q[j];
            } else if (q[j] < m2) {
                m2 = q[j];
            }
        }
        if (q[0] == q[1] || q[0] == q[2] || q[0] == q[3] || q[1] == q[2] || q[1] == q[3] ||
            q[2] == q[3])
            return svam__fail(ctx, SVAM_E_BAD_MESH, "layers: tet %zu repeats a vertex", i);
        start[m1 + 1] += 3;
        start[m2 + 1] += 1;
    }
    return SVAM_OK;
}

svam_status svam_layers_tet_neighbors(svam_ctx *ctx, const svam_tetmesh *m, uint32_t **neighbors)
{
    size_t nf, i, *start = NULL;
    face_rec *rec = NULL;
    uint32_t *nb = NULL;
    svam_status st = SVAM_OK;
    *neighbors = NULL;
    if (!m || (m->nt && !m->T))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: NULL tet mesh");
    if (m->nt > UINT32_MAX / 4)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: %zu tets exceed 32-bit face ids",
                          m->nt);
    nf = 4 * m->nt;
    for (i = 0; i < nf; i++)
        if (m->T[i] >= m->nv)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: tet %zu uses vertex %u, only %zu "
                              "vertices", i / 4, m->T[i], m->nv);
    start = (size_t *)svam__calloc(ctx, m->nv + 1, sizeof *start);
    rec = (face_rec *)svam__malloc_array(ctx, nf, sizeof *rec);
    nb = (uint32_t *)svam__malloc_array(ctx, nf, sizeof *nb);
    if (!start || !rec || !nb) {
        st = svam__nomem(ctx, "tet neighbours");
        goto done;
    }
    st = count_buckets(ctx, m, start);
    if (st)
        goto done;
    for (i = 0; i < m->nv; i++)
        start[i + 1] += start[i];
    for (i = 0; i < nf; i++) {
        uint32_t s[3];
        face_rec r;
        face_sorted(m->T + 4 * (i / 4), (int)(i & 3), s);
        r.key = (uint64_t)s[1] << 32 | s[2];
        r.f = (uint32_t)i;
        rec[start[s[0]]++] = r;
        nb[i] = SVAM_LAYERS_NO_TET;
    }
    /* start[v] now ends bucket v; bucket v begins where bucket v−1 ended. */
    for (i = 0; i < m->nv && !st; i++) {
        size_t b0 = i ? start[i - 1] : 0;
        st = match_bucket(ctx, rec + b0, start[i] - b0, (uint32_t)i, nb);
    }
done:
    svam__free(ctx, start);
    svam__free(ctx, rec);
    if (st) {
        svam__free(ctx, nb);
        return st;
    }
    *neighbors = nb;
    return SVAM_OK;
}

void svam_layers_neighbors_free(svam_ctx *ctx, uint32_t *neighbors)
{
    svam__free(ctx, neighbors);
}
