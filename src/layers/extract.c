/* layers/extract.c — marching tetrahedra over intervals: level polygons and clipped
 * domain-boundary faces of every tet, with points keyed by (edge, level).
 * Based on: marching tetrahedra (Doi & Koide 1991) and interval volumes (Nielson & Sung
 * 1997); symbolic perturbation of ties (a value equal to a level counts as above). */
#include "layers/internal.h"
#include <float.h>
#include <math.h>

/* For each local vertex i, an even permutation (i, j, k, l) of 0..3: the face (j, k, l)
 * is then the outward face opposite i of a positively oriented tet. */
static const uint8_t even_from[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 0, 1, 3}, {3, 0, 2, 1}};
/* For a below pair {i, j} (bitmask index), an even permutation (i, j, k, l). */
static const uint8_t even_pair[16][4] = {
    [3] = {0, 1, 2, 3}, [5] = {0, 2, 3, 1}, [9] = {0, 3, 1, 2},
    [6] = {1, 2, 0, 3}, [10] = {1, 3, 2, 0}, [12] = {2, 3, 0, 1}};

svam_status svam__lx_init(svam__lx *x, svam_ctx *ctx, const svam_tetmesh *m, const double *u)
{
    size_t i;
    memset(x, 0, sizeof *x);
    x->ctx = ctx;
    x->m = m;
    x->u = u;
    svam__vec_init(&x->pts.xyz, 3 * sizeof(double));
    svam__vec_init(&x->pts.is_vertex, 1);
    svam__vec_init(&x->tris[0], sizeof(svam__ltri));
    svam__vec_init(&x->tris[1], sizeof(svam__ltri));
    svam__vec_init(&x->pts.nodes, sizeof(svam__lnode));
    x->pts.vmap = (uint32_t *)svam__malloc_array(ctx, m->nv ? m->nv : 1, 2 * sizeof(uint32_t));
    if (!x->pts.vmap)
        return svam__nomem(ctx, "vertex map");
    for (i = 0; i < m->nv; i++) {
        x->pts.vmap[2 * i] = 0;
        x->pts.vmap[2 * i + 1] = UINT32_MAX;
    }
    return SVAM_OK;
}

void svam__lx_free(svam__lx *x)
{
    svam__vec_free(x->ctx, &x->pts.xyz);
    svam__vec_free(x->ctx, &x->pts.is_vertex);
    svam__vec_free(x->ctx, &x->tris[0]);
    svam__vec_free(x->ctx, &x->tris[1]);
    svam__vec_free(x->ctx, &x->pts.nodes);
    svam__free(x->ctx, x->pts.vmap);
    x->pts.vmap = NULL;
}

static svam_status new_point(svam__lx *x, const double p[3], uint8_t is_vertex, uint32_t *id)
{
    svam_status st;
    if (x->pts.xyz.len >= UINT32_MAX - 1)
        return svam__fail(x->ctx, SVAM_E_INVALID_ARG, "layers: more than 2^32-2 output vertices");
    *id = (uint32_t)x->pts.xyz.len;
    st = svam__vec_push(x->ctx, &x->pts.is_vertex, &is_vertex, 1);
    if (!st)
        st = svam__vec_push(x->ctx, &x->pts.xyz, p, 1);
    if (st && x->pts.is_vertex.len > x->pts.xyz.len)
        x->pts.is_vertex.len--;
    return st;
}

svam_status svam__lx_vertex(svam__lx *x, uint32_t v, uint32_t *id)
{
    svam_status st;
    if (x->pts.vmap[2 * (size_t)v]) {
        *id = x->pts.vmap[2 * (size_t)v] - 1;
        return SVAM_OK;
    }
    st = new_point(x, x->m->V + 3 * (size_t)v, 1, id);
    if (!st)
        x->pts.vmap[2 * (size_t)v] = *id + 1;
    return st;
}

/* Largest coordinate difference. */
static double dist_inf(const double *a, const double *b)
{
    double d = fabs(a[0] - b[0]), e = fabs(a[1] - b[1]), f = fabs(a[2] - b[2]);
    return d > e ? (d > f ? d : f) : (e > f ? e : f);
}

static double norm_inf(const double *a)
{
    double d = fabs(a[0]), e = fabs(a[1]), f = fabs(a[2]);
    return d > e ? (d > f ? d : f) : (e > f ? e : f);
}

/* The end an interpolated point q is within a few ulps of (lo or hi), else UINT32_MAX.
 * Closer than that, rounding alone would decide whether nearby triangles have zero area
 * or share coordinates, so the point is taken to be that vertex. */
static uint32_t snap_end(const double *q, const double *va, const double *vb, uint32_t lo,
                         uint32_t hi)
{
    double na = norm_inf(va), nb = norm_inf(vb);
    double tol = 64.0 * DBL_EPSILON * (na > nb ? na : nb);
    if (dist_inf(q, va) <= tol)
        return lo;
    if (dist_inf(q, vb) <= tol)
        return hi;
    return UINT32_MAX;
}

/* The point already made for edge (a < b) at level k, if any. */
static int edge_point_find(const svam__lpoints *p, uint32_t a, uint32_t b, uint32_t k,
                           uint32_t *id)
{
    const svam__lnode *nodes = (const svam__lnode *)p->nodes.data;
    uint32_t n;
    for (n = p->vmap[2 * (size_t)a + 1]; n != UINT32_MAX; n = nodes[n].next)
        if (nodes[n].b == b && nodes[n].k == k) {
            *id = nodes[n].id;
            return 1;
        }
    return 0;
}

/* Make the point of level k on the edge lo (below) → hi (above): interpolated from the
 * lower vertex, whichever tet asks first, or an end of the edge when it rounds there. */
static svam_status edge_point_make(svam__lx *x, uint32_t lo, uint32_t hi, uint32_t k,
                                   uint32_t *id)
{
    const double *va = x->m->V + 3 * (size_t)lo, *vb = x->m->V + 3 * (size_t)hi;
    double t = (x->lev[k] - x->u[lo]) / (x->u[hi] - x->u[lo]), q[3];
    uint32_t end;
    int i;
    for (i = 0; i < 3; i++)
        q[i] = va[i] + t * (vb[i] - va[i]);
    end = snap_end(q, va, vb, lo, hi);
    if (end == UINT32_MAX)
        return new_point(x, q, 0, id);
    x->collapsed = 1;
    return svam__lx_vertex(x, end, id);
}

svam_status svam__lx_edge(svam__lx *x, uint32_t lo, uint32_t hi, uint32_t k, uint32_t *id)
{
    svam__lpoints *p = &x->pts;
    uint32_t a = lo < hi ? lo : hi, b = lo < hi ? hi : lo;
    svam__lnode *node;
    svam_status st;
    if (x->u[hi] == x->lev[k]) { /* the level passes through the upper vertex itself */
        x->collapsed = 1;
        return svam__lx_vertex(x, hi, id);
    }
    if (edge_point_find(p, a, b, k, id))
        return SVAM_OK;
    if (p->nodes.len >= UINT32_MAX - 1)
        return svam__fail(x->ctx, SVAM_E_INVALID_ARG, "layers: more than 2^32-2 edge points");
    st = svam__vec_reserve(x->ctx, &p->nodes, p->nodes.len + 1);
    if (!st)
        st = edge_point_make(x, lo, hi, k, id);
    if (st)
        return st;
    node = &SVAM__VEC_AT(&p->nodes, svam__lnode, p->nodes.len);
    node->b = b;
    node->k = k;
    node->id = *id;
    node->next = p->vmap[2 * (size_t)a + 1];
    p->vmap[2 * (size_t)a + 1] = (uint32_t)p->nodes.len++;
    return SVAM_OK;
}

svam_status svam__lx_level_polygon(svam__lx *x, uint32_t t, const uint32_t c[4], uint32_t k,
                                   uint32_t *p, int *n)
{
    const uint32_t *q = x->m->T + 4 * (size_t)t;
    unsigned below = 0;
    int i, nb = 0;
    svam_status st = SVAM_OK;
    for (i = 0; i < 4; i++)
        if (c[i] <= k) {
            below |= 1u << i;
            nb++;
        }
    if (nb == 1 || nb == 3) {
        /* One vertex alone on its side: a triangle around it, oriented like the outward
         * face opposite it (normal away from it), reversed when it is the one above. */
        int lone = 0;
        const uint8_t *e;
        while (((below >> lone) & 1u) != (nb == 1 ? 1u : 0u))
            lone++;
        e = even_from[lone];
        for (i = 0; i < 3 && !st; i++) {
            int o = nb == 1 ? e[1 + i] : e[3 - i];
            st = nb == 1 ? svam__lx_edge(x, q[lone], q[o], k, &p[i])
                         : svam__lx_edge(x, q[o], q[lone], k, &p[i]);
        }
        *n = 3;
        return st;
    } else {
        /* Below {i, j}, above {k, l} with (i, j, k, l) even: the cycle ik, il, jl, jk has
         * its normal towards {k, l}. */
        const uint8_t *e = even_pair[below];
        st = svam__lx_edge(x, q[e[0]], q[e[2]], k, &p[0]);
        if (!st)
            st = svam__lx_edge(x, q[e[0]], q[e[3]], k, &p[1]);
        if (!st)
            st = svam__lx_edge(x, q[e[1]], q[e[3]], k, &p[2]);
        if (!st)
            st = svam__lx_edge(x, q[e[1]], q[e[2]], k, &p[3]);
        *n = 4;
        return st;
    }
}

svam_status svam__lx_emit(svam__lx *x, int out, const uint32_t *p, int n, int reverse,
                          uint32_t tet, int32_t level)
{
    uint32_t r[8];
    int m = 0, i;
    svam_status st;
    for (i = 0; i < n; i++)
        if (m == 0 || r[m - 1] != p[i])
            r[m++] = p[i];
    while (m > 1 && r[m - 1] == r[0])
        m--;
    if (m < 3)
        return SVAM_OK;
    st = svam__vec_reserve(x->ctx, &x->tris[out], x->tris[out].len + (size_t)(m - 2));
    if (st)
        return st;
    for (i = 1; i + 1 < m; i++) {
        svam__ltri *tr;
        if (r[i] == r[0] || r[i + 1] == r[0])
            continue;
        tr = &SVAM__VEC_AT(&x->tris[out], svam__ltri, x->tris[out].len++);
        tr->v[0] = r[0];
        tr->v[1] = reverse ? r[i + 1] : r[i];
        tr->v[2] = reverse ? r[i] : r[i + 1];
        tr->tet = tet;
        tr->level = level;
    }
    return SVAM_OK;
}

void svam__lx_face_vertices(const svam__lx *x, uint32_t t, int face, uint32_t v[3])
{
    const uint32_t *q = x->m->T + 4 * (size_t)t;
    const uint8_t *e = even_from[face];
    v[0] = q[e[1]];
    v[1] = q[e[2]];
    v[2] = q[e[3]];
}

svam_status svam__lx_clip_face(svam__lx *x, uint32_t t, int face, const uint32_t c[4])
{
    const uint32_t *q = x->m->T + 4 * (size_t)t;
    const uint8_t *e = even_from[face];
    uint32_t lo = c[e[1]], hi = c[e[1]], j;
    svam_status st = SVAM_OK;
    int s;
    for (s = 2; s <= 3; s++) {
        lo = c[e[s]] < lo ? c[e[s]] : lo;
        hi = c[e[s]] > hi ? c[e[s]] : hi;
    }
    /* The part of the face in band j, walked in the face's outward order: its vertices
     * in band j and the points where levels j−1 and j cross its edges. */
    for (j = lo; j <= hi && !st; j++) {
        uint32_t p[8];
        int n = 0;
        for (s = 0; s < 3 && !st; s++) {
            int a = e[1 + s], b = e[1 + (s + 1) % 3];
            uint32_t ca = c[a], cb = c[b];
            if (ca == j)
                st = svam__lx_vertex(x, q[a], &p[n++]);
            if (!st && ca < cb) {
                if (ca < j && j <= cb)
                    st = svam__lx_edge(x, q[a], q[b], j - 1, &p[n++]);
                if (!st && ca <= j && j < cb)
                    st = svam__lx_edge(x, q[a], q[b], j, &p[n++]);
            } else if (!st && ca > cb) {
                if (cb <= j && j < ca)
                    st = svam__lx_edge(x, q[b], q[a], j, &p[n++]);
                if (!st && cb < j && j <= ca)
                    st = svam__lx_edge(x, q[b], q[a], j - 1, &p[n++]);
            }
        }
        if (!st)
            st = svam__lx_emit(x, (int)(j & 1u), p, n, 0, t, SVAM_LAYERS_FACE_CODE(face));
    }
    return st;
}
