/* layers/manifold.c — from raw triangles to a 2-manifold mesh: cancel coincident opposite
 * pairs, pair the triangles around every edge, give each vertex fan its own vertex.
 * Based on: the chain view of marching volumes (the raw output is a 2-cycle, so every
 * edge is used equally often in both directions); pairing around an edge by angle so that
 * each pair bounds one wedge of solid; splitting vertices per fan (cycles of corners). */
#include "layers/internal.h"
#include <math.h>
#include <stdlib.h>

typedef struct tri_key {
    uint32_t s[3];   /* sorted vertex ids */
    uint32_t idx;
    uint32_t even;   /* 1 when v is a rotation of s */
} tri_key;

static int tri_key_cmp(const void *pa, const void *pb)
{
    const tri_key *x = (const tri_key *)pa, *y = (const tri_key *)pb;
    int i;
    for (i = 0; i < 3; i++)
        if (x->s[i] != y->s[i])
            return x->s[i] < y->s[i] ? -1 : 1;
    return x->idx < y->idx ? -1 : (x->idx > y->idx);
}

static tri_key make_key(const svam__ltri *t, uint32_t idx)
{
    tri_key k;
    int m = 0, i;
    for (i = 1; i < 3; i++)
        if (t->v[i] < t->v[m])
            m = i;
    k.s[0] = t->v[m];
    k.s[1] = t->v[(m + 1) % 3];
    k.s[2] = t->v[(m + 2) % 3];
    k.even = k.s[1] < k.s[2];
    if (!k.even) {
        uint32_t tmp = k.s[1];
        k.s[1] = k.s[2];
        k.s[2] = tmp;
    }
    k.idx = idx;
    return k;
}

/* Within a group of equal vertex sets, drop one even and one odd copy at a time. */
static void cancel_group(const tri_key *g, size_t n, uint8_t *drop)
{
    size_t i, j;
    for (i = 0; i < n; i++) {
        if (drop[g[i].idx])
            continue;
        for (j = i + 1; j < n; j++)
            if (!drop[g[j].idx] && g[j].even != g[i].even) {
                drop[g[i].idx] = drop[g[j].idx] = 1;
                break;
            }
    }
}

svam_status svam__layers_cancel_pairs(svam_ctx *ctx, const svam__lpoints *pts, svam__vec *tris)
{
    size_t n = tris->len, nk = 0, i, j, w;
    svam__ltri *t = (svam__ltri *)tris->data;
    const uint8_t *isv = (const uint8_t *)pts->is_vertex.data;
    tri_key *k;
    uint8_t *drop;
    for (i = 0; i < n; i++)
        nk += isv[t[i].v[0]] && isv[t[i].v[1]] && isv[t[i].v[2]];
    if (nk < 2)
        return SVAM_OK;
    k = (tri_key *)svam__malloc_array(ctx, nk, sizeof *k);
    drop = (uint8_t *)svam__calloc(ctx, n, 1);
    if (!k || !drop) {
        svam__free(ctx, k);
        svam__free(ctx, drop);
        return svam__nomem(ctx, "triangle keys");
    }
    for (i = j = 0; i < n; i++)
        if (isv[t[i].v[0]] && isv[t[i].v[1]] && isv[t[i].v[2]])
            k[j++] = make_key(&t[i], (uint32_t)i);
    qsort(k, nk, sizeof *k, tri_key_cmp);
    for (i = 0; i < nk; i = j) {
        for (j = i + 1; j < nk && memcmp(k[j].s, k[i].s, sizeof k[i].s) == 0; j++)
            ;
        if (j - i > 1)
            cancel_group(k + i, j - i, drop);
    }
    for (i = w = 0; i < n; i++)
        if (!drop[i])
            t[w++] = t[i];
    tris->len = w;
    svam__free(ctx, k);
    svam__free(ctx, drop);
    return SVAM_OK;
}

/* ---- Edge table and pairing ------------------------------------------------------ */

typedef struct edge_slot {
    uint32_t a, b;   /* a < b */
    uint32_t head;   /* first half-edge, UINT32_MAX = empty slot */
    uint32_t count;
} edge_slot;

typedef struct pairing {
    svam_ctx *ctx;
    const double *P;        /* point coordinates */
    const svam__ltri *t;
    size_t nt;
    uint32_t *next;         /* #3nt: next half-edge of the same edge */
    uint32_t *mate;         /* #3nt: the half-edge paired with h */
    uint32_t *corner;       /* #3nt: fan label of corner 3t+c (at vertex v[c]) */
    uint32_t *out_start;    /* #points+1: half-edges leaving point v are */
    uint32_t *out_list;     /* out_list[out_start[v] .. out_start[v+1]) */
    uint32_t *out_to;       /* parallel to out_list: the point each one enters */
    size_t npoints;
} pairing;

static uint32_t he_from(const pairing *p, uint32_t h)
{
    return p->t[h / 3].v[h % 3];
}

static uint32_t he_to(const pairing *p, uint32_t h)
{
    return p->t[h / 3].v[(h % 3 + 1) % 3];
}

/* Half-edges grouped by the point they leave (a counting sort). */
static void build_out_lists(pairing *p)
{
    uint32_t h;
    size_t v;
    memset(p->out_start, 0, (p->npoints + 1) * sizeof(uint32_t));
    for (h = 0; h < 3 * p->nt; h++)
        p->out_start[he_from(p, h) + 1]++;
    for (v = 0; v < p->npoints; v++)
        p->out_start[v + 1] += p->out_start[v];
    for (h = 0; h < 3 * p->nt; h++) {
        uint32_t at = p->out_start[he_from(p, h)]++;
        p->out_list[at] = h;
        p->out_to[at] = he_to(p, h);
    }
    for (v = p->npoints; v > 0; v--)
        p->out_start[v] = p->out_start[v - 1];
    p->out_start[0] = 0;
}

/* 1 when h's edge is used exactly once each way; *twin is then the other use. */
static int simple_twin(const pairing *p, uint32_t h, uint32_t *twin)
{
    uint32_t a = he_from(p, h), b = he_to(p, h), i, n = 0;
    for (i = p->out_start[b]; i < p->out_start[b + 1]; i++)
        if (p->out_to[i] == a) {
            *twin = p->out_list[i];
            n++;
        }
    if (n != 1)
        return 0;
    for (i = p->out_start[a]; i < p->out_start[a + 1]; i++)
        if (p->out_to[i] == b && p->out_list[i] != h)
            return 0;
    return 1;
}

/* The uses of edge {from(h), to(h)}: linked through next[], counted by direction. */
static edge_slot gather_edge(pairing *p, uint32_t h, uint32_t *up, uint32_t *down)
{
    uint32_t a = he_from(p, h), b = he_to(p, h), i, v, w;
    edge_slot e;
    int side;
    e.a = a < b ? a : b;
    e.b = a < b ? b : a;
    e.head = UINT32_MAX;
    e.count = 0;
    *up = *down = 0;
    for (side = 0; side < 2; side++) {
        v = side ? e.b : e.a;
        w = side ? e.a : e.b;
        for (i = p->out_start[v]; i < p->out_start[v + 1]; i++) {
            uint32_t g;
            if (p->out_to[i] != w)
                continue;
            g = p->out_list[i];
            p->next[g] = e.head;
            e.head = g;
            e.count++;
            if (side)
                ++*down;
            else
                ++*up;
        }
    }
    return e;
}

typedef struct he_angle {
    double angle;
    uint32_t h;
    int up;          /* 1 when the half-edge runs a → b */
} he_angle;

static int he_angle_cmp(const void *pa, const void *pb)
{
    const he_angle *x = (const he_angle *)pa, *y = (const he_angle *)pb;
    if (x->angle != y->angle)
        return x->angle < y->angle ? -1 : 1;
    return x->h < y->h ? -1 : (x->h > y->h);
}

static double dot3(const double *x, const double *y)
{
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
}

static void cross3(const double *x, const double *y, double *z)
{
    z[0] = x[1] * y[2] - x[2] * y[1];
    z[1] = x[2] * y[0] - x[0] * y[2];
    z[2] = x[0] * y[1] - x[1] * y[0];
}

/* Angle of each half-edge's triangle around the axis a → b. */
static void edge_angles(const pairing *p, const edge_slot *e, he_angle *w)
{
    const double *pa = p->P + 3 * (size_t)e->a, *pb = p->P + 3 * (size_t)e->b;
    double ax[3], n1[3], n2[3], pick[3] = {0, 0, 0}, len;
    uint32_t h;
    int i, m = 0;
    for (i = 0; i < 3; i++)
        ax[i] = pb[i] - pa[i];
    for (i = 1; i < 3; i++)
        if (fabs(ax[i]) < fabs(ax[m]))
            m = i;
    pick[m] = 1.0;
    cross3(ax, pick, n1);
    cross3(ax, n1, n2);
    len = sqrt(dot3(ax, ax));
    for (i = 0, h = e->head; h != UINT32_MAX; h = p->next[h], i++) {
        const svam__ltri *t = &p->t[h / 3];
        const double *px = p->P + 3 * (size_t)t->v[(h % 3 + 2) % 3];
        double d[3];
        int k;
        for (k = 0; k < 3; k++)
            d[k] = px[k] - pa[k];
        w[i].angle = atan2(dot3(d, n2) / len, dot3(d, n1));
        w[i].h = h;
        w[i].up = he_from(p, h) == e->a;
    }
}

/* Pair the n > 2 uses of edge e. The solid lies clockwise (smaller angle) of a triangle
 * using a → b, so each such use pairs with its angular predecessor: each pair bounds one
 * wedge of solid. */
static svam_status pair_nonmanifold(pairing *p, const edge_slot *e, svam__vec *tmp)
{
    he_angle *w;
    size_t n = e->count, i, nup = 0;
    int alternating = 1;
    svam_status st = svam__vec_reserve(p->ctx, tmp, 2 * n);
    if (st)
        return st;
    w = (he_angle *)tmp->data;
    edge_angles(p, e, w);
    qsort(w, n, sizeof *w, he_angle_cmp);
    for (i = 0; i < n; i++) {
        nup += (size_t)w[i].up;
        if (w[i].up == w[(i + 1) % n].up)
            alternating = 0;
    }
    if (2 * nup != n)
        return svam__fail(p->ctx, SVAM_E_INTERNAL, "layers: edge (%u, %u) is used %zu times a->b "
                          "and %zu times b->a", e->a, e->b, nup, n - nup);
    if (alternating) {
        for (i = 0; i < n; i++)
            if (w[i].up) {
                uint32_t other = w[(i + n - 1) % n].h;
                p->mate[w[i].h] = other;
                p->mate[other] = w[i].h;
            }
        return SVAM_OK;
    }
    /* Angles too close to order reliably: any balanced pairing keeps the mesh manifold. */
    {
        size_t iu = 0, id = 0, k = 0;
        he_angle *o = w + n;
        for (;;) {
            while (iu < n && !w[iu].up)
                iu++;
            while (id < n && w[id].up)
                id++;
            if (iu >= n || id >= n)
                break;
            o[k].h = w[iu].h; /* (up, down) pairs in angular order */
            o[k + 1].h = w[id].h;
            k += 2;
            iu++;
            id++;
        }
        for (k = 0; k < n; k += 2) {
            uint32_t up = o[k].h, down = o[k + 1].h;
            p->mate[up] = down;
            p->mate[down] = up;
        }
    }
    return SVAM_OK;
}

#define SVAM__PENDING (UINT32_MAX - 1)

/* Mate every half-edge of an edge used exactly twice (once each way); collect the other
 * edges (used 2k > 2 times, k each way) in multi for pair_nonmanifold. */
static svam_status pair_edges(pairing *p, svam__vec *multi)
{
    uint32_t h, up, down;
    for (h = 0; h < 3 * p->nt; h++)
        p->mate[h] = UINT32_MAX;
    for (h = 0; h < 3 * p->nt; h++) {
        edge_slot e;
        uint32_t g;
        svam_status st;
        if (p->mate[h] != UINT32_MAX)
            continue;
        if (simple_twin(p, h, &g)) {
            p->mate[h] = g;
            p->mate[g] = h;
            continue;
        }
        e = gather_edge(p, h, &up, &down);
        if (up != down)
            return svam__fail(p->ctx, SVAM_E_INTERNAL, "layers: output edge (%u, %u) is used %u "
                              "times one way and %u times the other", e.a, e.b, up, down);
        for (g = e.head; g != UINT32_MAX; g = p->next[g])
            p->mate[g] = SVAM__PENDING;
        st = svam__vec_push(p->ctx, multi, &e, 1);
        if (st)
            return st;
    }
    return SVAM_OK;
}

static uint32_t he_next(uint32_t h)
{
    return h / 3 * 3 + (h % 3 + 1) % 3;
}

/* Label each corner with its fan: around a vertex, a corner's outgoing half-edge and its
 * mate lead to the next corner (he_next(mate[c]) is at the same vertex); with every
 * half-edge mated to an opposite one this is a permutation, whose cycles are the fans.
 * A fan is labelled by its smallest corner, so labels follow corner order. */
static void join_fans(pairing *p)
{
    uint32_t h, c, nh = (uint32_t)(3 * p->nt);
    for (h = 0; h < nh; h++)
        p->corner[h] = UINT32_MAX;
    for (h = 0; h < nh; h++) {
        if (p->corner[h] != UINT32_MAX)
            continue;
        c = h;
        do {
            p->corner[c] = h;
            c = he_next(p->mate[c]);
        } while (c != h);
    }
}

/* 1 when two pairs of the edge still end at the same two vertex copies. */
static int edge_still_shared(pairing *p, const edge_slot *e)
{
    uint32_t h, g;
    for (h = e->head; h != UINT32_MAX; h = p->next[h]) {
        uint32_t ha, hb;
        if (he_from(p, h) != e->a)
            continue;
        ha = p->corner[h];
        hb = p->corner[he_next(h)];
        for (g = p->next[h]; g != UINT32_MAX; g = p->next[g])
            if (he_from(p, g) == e->a && p->corner[g] == ha && p->corner[he_next(g)] == hb)
                return 1;
    }
    return 0;
}

/* Re-pair the uses of edge e so that each pair closes its own fan at vertex `at`. Around
 * `at`, stepping from a corner over its outgoing half-edge to the neighbour's corner
 * follows a path of triangles that starts at a use of e coming into `at` and ends at a use
 * of e going out of it; pairing the two ends of every path makes each path one fan, so
 * `at` gets one copy per pair and the pairs no longer share both vertex copies. */
static svam_status close_paths_at(pairing *p, const edge_slot *e, uint32_t at)
{
    uint32_t other = at == e->a ? e->b : e->a, g, c;
    size_t guard;
    for (g = e->head; g != UINT32_MAX; g = p->next[g]) {
        if (he_from(p, g) != other)
            continue;
        c = he_next(g);
        for (guard = 0; he_to(p, c) != other; guard++) {
            if (guard > 3 * p->nt)
                return svam__fail(p->ctx, SVAM_E_INTERNAL, "layers: fan walk around vertex %u "
                                  "does not return to edge (%u, %u)", at, e->a, e->b);
            c = he_next(p->mate[c]);
        }
        p->mate[c] = g;
        p->mate[g] = c;
    }
    return SVAM_OK;
}

/* Pair the uses of non-manifold edges by angle (each pair bounds one wedge of solid),
 * then, for every edge whose pairs the vertex copies do not separate (its endpoints keep
 * one fan that passes the edge twice), re-pair it around one endpoint (alternately a and
 * b) until every edge is separated. */
static svam_status choose_pairings(pairing *p, const svam__vec *multi)
{
    svam__vec tmp;
    svam_status st = SVAM_OK;
    size_t i;
    int round, shared = 1;
    svam__vec_init(&tmp, sizeof(he_angle));
    for (i = 0; i < multi->len && !st; i++)
        st = pair_nonmanifold(p, &SVAM__VEC_AT(multi, edge_slot, i), &tmp);
    svam__vec_free(p->ctx, &tmp);
    for (round = 0; round < 16 && shared && !st; round++) {
        shared = 0;
        join_fans(p);
        for (i = 0; i < multi->len && !st; i++) {
            const edge_slot *e = &SVAM__VEC_AT(multi, edge_slot, i);
            if (edge_still_shared(p, e)) {
                shared = 1;
                st = close_paths_at(p, e, round % 2 ? e->b : e->a);
            }
        }
    }
    if (!st && shared) {
        join_fans(p);
        for (i = 0, round = 0; i < multi->len; i++)
            round += edge_still_shared(p, &SVAM__VEC_AT(multi, edge_slot, i));
        svam__log(p->ctx, 1, "layers: %d edges where layers touch stay shared by two "
                  "sheets (the output is closed but not 2-manifold there)", round);
    }
    return st;
}

/* Number the vertex copies (keys: a fan label per corner, or the point itself) in order
 * of first use into out->T; returns the count, or SIZE_MAX when it exceeds 32-bit ids. */
static size_t number_vertices(const svam__ltri *t, size_t nt, const uint32_t *key,
                              uint32_t *map, size_t nkeys, uint32_t *T)
{
    size_t i, nv = 0;
    int c;
    for (i = 0; i < nkeys; i++)
        map[i] = UINT32_MAX;
    for (i = 0; i < nt; i++)
        for (c = 0; c < 3; c++) {
            uint32_t k = key ? key[3 * i + (size_t)c] : t[i].v[c];
            if (map[k] == UINT32_MAX)
                map[k] = (uint32_t)nv++;
            T[3 * i + (size_t)c] = map[k];
        }
    return nv;
}

static svam_status write_mesh(svam_ctx *ctx, const double *P, const svam__ltri *t, size_t nt,
                              const uint32_t *key, size_t nkeys, svam_mesh *mesh,
                              uint32_t **tri_tet, int32_t **tri_level)
{
    uint32_t *map = NULL, *tt = NULL;
    int32_t *tl = NULL;
    svam_mesh out = {NULL, NULL, 0, 0};
    size_t i;
    int c;
    if (nt == 0)
        return SVAM_OK;
    map = (uint32_t *)svam__malloc_array(ctx, nkeys, sizeof *map);
    out.T = (uint32_t *)svam__malloc_array(ctx, nt, 3 * sizeof(uint32_t));
    if (map && out.T) {
        out.nt = nt;
        out.nv = number_vertices(t, nt, key, map, nkeys, out.T);
        out.V = (double *)svam__malloc_array(ctx, out.nv, 3 * sizeof(double));
        tt = tri_tet ? (uint32_t *)svam__malloc_array(ctx, nt, sizeof *tt) : NULL;
        tl = tri_level ? (int32_t *)svam__malloc_array(ctx, nt, sizeof *tl) : NULL;
    }
    svam__free(ctx, map);
    if (!out.V || (tri_tet && !tt) || (tri_level && !tl)) {
        svam_mesh_free(ctx, &out);
        svam__free(ctx, tt);
        svam__free(ctx, tl);
        return svam__nomem(ctx, "layer meshes");
    }
    for (i = 0; i < nt; i++) {
        for (c = 0; c < 3; c++)
            memcpy(out.V + 3 * (size_t)out.T[3 * i + (size_t)c], P + 3 * (size_t)t[i].v[c],
                   3 * sizeof(double));
        if (tt)
            tt[i] = t[i].tet;
        if (tl)
            tl[i] = t[i].level;
    }
    *mesh = out;
    if (tri_tet)
        *tri_tet = tt;
    if (tri_level)
        *tri_level = tl;
    return SVAM_OK;
}

/* Allocate the pairing arrays for tris (points < npoints) and group the half-edges by
 * the point they leave. */
static svam_status pairing_open(svam_ctx *ctx, pairing *p, const double *P, const svam__vec *tris,
                                size_t npoints)
{
    size_t nh = 3 * tris->len, n = nh ? nh : 1;
    memset(p, 0, sizeof *p);
    p->ctx = ctx;
    p->P = P;
    p->t = (const svam__ltri *)tris->data;
    p->nt = tris->len;
    p->npoints = npoints;
    if (tris->len > UINT32_MAX / 6)
        return svam__fail(ctx, SVAM_E_LIMIT, "layers: %zu triangles exceed 32-bit ids", tris->len);
    p->next = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    p->mate = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    p->corner = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    p->out_list = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    p->out_to = (uint32_t *)svam__malloc_array(ctx, n, sizeof(uint32_t));
    p->out_start = (uint32_t *)svam__malloc_array(ctx, npoints + 1, sizeof(uint32_t));
    if (!p->next || !p->mate || !p->corner || !p->out_list || !p->out_to || !p->out_start)
        return svam__nomem(ctx, "edge pairing");
    build_out_lists(p);
    return SVAM_OK;
}

static void pairing_close(pairing *p)
{
    svam__free(p->ctx, p->next);
    svam__free(p->ctx, p->mate);
    svam__free(p->ctx, p->corner);
    svam__free(p->ctx, p->out_list);
    svam__free(p->ctx, p->out_to);
    svam__free(p->ctx, p->out_start);
    memset(p, 0, sizeof *p);
}

/* With mates and fan labels set: *yes = every vertex has one fan. */
static svam_status single_fans(pairing *p, int *yes)
{
    uint32_t *first = (uint32_t *)svam__malloc_array(p->ctx, p->npoints ? p->npoints : 1,
                                                     sizeof *first);
    uint32_t h;
    size_t v;
    if (!first)
        return svam__nomem(p->ctx, "boundary check");
    for (v = 0; v < p->npoints; v++)
        first[v] = UINT32_MAX;
    *yes = 1;
    for (h = 0; h < 3 * p->nt && *yes; h++) {
        uint32_t a = he_from(p, h);
        if (first[a] == UINT32_MAX)
            first[a] = p->corner[h];
        else if (first[a] != p->corner[h])
            *yes = 0;
    }
    svam__free(p->ctx, first);
    return SVAM_OK;
}

svam_status svam__layers_is_manifold(svam_ctx *ctx, const svam__vec *tris, size_t npoints,
                                     int *yes)
{
    pairing p;
    uint32_t h, g;
    svam_status st = pairing_open(ctx, &p, NULL, tris, npoints);
    *yes = 0;
    for (h = 0; h < 3 * p.nt && !st; h++)
        p.mate[h] = UINT32_MAX;
    for (h = 0; h < 3 * p.nt && !st; h++) {
        if (p.mate[h] != UINT32_MAX)
            continue;
        if (!simple_twin(&p, h, &g))
            break;
        p.mate[h] = g;
        p.mate[g] = h;
    }
    if (!st && h == 3 * p.nt) {
        join_fans(&p);
        st = single_fans(&p, yes);
    }
    pairing_close(&p);
    return st;
}

svam_status svam__layers_assemble(svam_ctx *ctx, const svam__lpoints *pts, const svam__vec *tris,
                                  int manifold, svam_mesh *mesh, uint32_t **tri_tet,
                                  int32_t **tri_level)
{
    pairing p;
    svam_status st;
    svam__vec multi;
    memset(mesh, 0, sizeof *mesh);
    if (tri_tet)
        *tri_tet = NULL;
    if (tri_level)
        *tri_level = NULL;
    if (!manifold)
        return write_mesh(ctx, (const double *)pts->xyz.data, (const svam__ltri *)tris->data,
                          tris->len, NULL, pts->xyz.len, mesh, tri_tet, tri_level);
    svam__vec_init(&multi, sizeof(edge_slot));
    st = pairing_open(ctx, &p, (const double *)pts->xyz.data, tris, pts->xyz.len);
    if (!st)
        st = pair_edges(&p, &multi);
    if (!st && multi.len)
        st = choose_pairings(&p, &multi);
    else if (!st)
        join_fans(&p);
    if (!st)
        st = write_mesh(ctx, p.P, p.t, p.nt, p.corner, 3 * p.nt, mesh, tri_tet, tri_level);
    svam__vec_free(ctx, &multi);
    pairing_close(&p);
    return st;
}
