/* voronoi/delaunay.c — incremental 3D Delaunay tetrahedralization with exact predicates.
 * Based on: Bowyer 1981 and Watson 1981 (cavity insertion); Amenta, Choi & Rote 2003
 * (BRIO); Devillers, Pion & Teillaud 2002 (visibility walk); Edelsbrunner & Mücke 1990
 * and Devillers & Teillaud 2011 (symbolic perturbation of the lifted coordinate, and the
 * treatment of the infinite vertex when a point lies in a hull facet's plane). */
#include "voronoi/internal.h"
#include "voronoi/filter.h"
#include "geom/predicates_internal.h"
#include <math.h>

#define INF 0xFFFFFFFFu        /* the infinite vertex */
#define DEAD 0xFFFFFFFEu       /* first vertex of a free slot */
#define MAX_TETS (1u << 29)
/* vertices and neighbours of a tet share one 32-byte record (one cache line access) */
#define TV(d, t) ((d)->tt + 8 * (size_t)(t))
#define TN(d, t) ((d)->tt + 8 * (size_t)(t) + 4)
#define TNP(d, packed) ((d)->tt[8 * (size_t)((packed) >> 2) + 4 + ((packed) & 3u)])
/* Bit 31 of a neighbour word is free (tets < 2^29): the first one flags "in the current
 * cavity", the second "tested, not in conflict", the third "tested, in conflict" (a
 * finite tet under a hull facet in p's plane, asked on behalf of the infinite tet over
 * it, which the search then reaches). All are cleared before the insertion ends (cavity
 * tets die; tested ones are the outer tets of the cavity faces or listed in xout). */
#define FLAG 0x80000000u
#define NB(d, t, k) (TN(d, t)[k] & ~FLAG)
#define IN_CAV(d, t) (TN(d, t)[0] & FLAG)
#define TESTED_OUT(d, t) (TN(d, t)[1] & FLAG)
#define TESTED_IN(d, t) (TN(d, t)[2] & FLAG)
#define XOUT 64 /* room for tets flagged "not in conflict" that may lie off the cavity */

typedef struct bface {
    uint32_t v[4];  /* the new tetrahedron (p already substituted at position f) */
    uint32_t f;     /* position of p */
    uint32_t outer; /* packed neighbour across face f (outside the cavity) */
    uint32_t id;    /* the new tetrahedron's slot */
    unsigned char loc[4]; /* local numbers of v[] (see number_boundary) */
} bface;

/* Cavities with fewer boundary vertices than this are linked through a KLOC×KLOC table
 * of directed edges (almost all); larger ones through the edge hash. */
#define KLOC 64

typedef struct dt {
    svam_ctx *ctx;
    const double *P;      /* #n×3 points in insertion order (spatially coherent) */
    const uint32_t *orig; /* #n insertion rank -> input index (the perturbation id) */
    int64_t *X; /* #n×3 the points in fixed point (or X[3v] = NOFIX), NULL if none is */
    size_t n;
    uint32_t *tt;   /* #cap×8: 4 vertices, then 4 packed neighbours (tet << 2 | face) */
    size_t nt, cap;
    svam__vec freel, stack, bnd;
    uint64_t *hkey;
    uint32_t *hval, *hstamp;
    size_t hcap, hmask; /* hmask + 1: the part of the table the current cavity uses */
    uint32_t hgen, last;
    uint32_t *vmark; /* #n per vertex: vgen << 8 | its local number in the current cavity */
    uint32_t vgen;
    uint32_t *etab; /* #KLOC×KLOC: the new face holding each directed boundary edge */
    uint32_t xout[XOUT], nxout; /* finite tets under hull facets flagged TESTED_OUT */
    uint64_t rng;
} dt;

#define NOFIX INT64_MIN /* X[3v] of a point that has no fixed-point image */

static const double *pt(const dt *d, uint32_t v) { return d->P + 3 * (size_t)v; }

/* The fixed-point images of the n points v[] in x[], if every one has one. */
static int fixed_pts(const dt *d, const uint32_t *v, int n, const int64_t **x)
{
    int i;
    if (!d->X)
        return 0;
    for (i = 0; i < n; i++) {
        x[i] = d->X + 3 * (size_t)v[i];
        if (x[i][0] == NOFIX)
            return 0;
    }
    return 1;
}

static int insphere_sos(const dt *d, const uint32_t *v, uint32_t p)
{
    const double *q[5];
    const int64_t *x[5];
    uint64_t id[5];
    uint32_t w[5];
    int i, f;
    for (i = 0; i < 4; i++)
        q[i] = pt(d, v[i]);
    q[4] = pt(d, p);
    f = vor_insphere_filter(q[0], q[1], q[2], q[3], q[4]);
    if (f)
        return f;
    for (i = 0; i < 4; i++)
        id[i] = d->orig[v[i]];
    id[4] = d->orig[p];
    /* exact in integers, zeros and perturbation included, for most surface samples */
    memcpy(w, v, 4 * sizeof *w);
    w[4] = p;
    if (fixed_pts(d, w, 5, x))
        return svam__insphere_sos_fixed(x, id);
    /* when the exact predicate factors, the double-double stage is (mostly) wasted */
    if (svam__insphere_sos_factored(q, id, &f))
        return f;
    f = vor_insphere_dd(q[0], q[1], q[2], q[3], q[4]);
    return f ? f : svam_insphere_sos(q, id);
}

/* Do four points share one coordinate exactly? Then they are coplanar: on faces parallel
 * to a coordinate plane a good part of all orientations are such exact zeros, which the
 * filter cannot decide; asked before it (a few comparisons). */
static int axis_coplanar(const double *const q[4])
{
    int k;
    for (k = 0; k < 3; k++)
        if (q[1][k] == q[0][k] && q[2][k] == q[0][k] && q[3][k] == q[0][k])
            return 1;
    return 0;
}

/* Orientation of tet t with its vertex f replaced by point p. */
static int orient_sub(const dt *d, const uint32_t *v, int f, uint32_t p)
{
    const double *q[4];
    const int64_t *x[4];
    uint32_t w[4];
    int i, s;
    for (i = 0; i < 4; i++) {
        w[i] = i == f ? p : v[i];
        q[i] = pt(d, w[i]);
    }
    if (axis_coplanar(q))
        return 0;
    s = vor_orient3d_filter(q[0], q[1], q[2], q[3]);
    if (s)
        return s;
    if (fixed_pts(d, w, 4, x))
        return svam__orient3d_fixed(x[0], x[1], x[2], x[3]);
    return VOR_ORIENT(q[0], q[1], q[2], q[3]);
}

/* Room for one more element at the end of v (NULL and *st set if there is none), without
 * a call in the common case: the insertion loop appends ~50 items, which the caller
 * stores by type (a memcpy of v->elem bytes would be a library call). */
static inline void *push_slot(svam_ctx *ctx, svam__vec *v, svam_status *st)
{
    if (v->len == v->cap && (*st = svam__vec_reserve(ctx, v, 2 * v->len + 16)) != SVAM_OK)
        return NULL;
    return (char *)v->data + v->elem * v->len++;
}

static int inf_pos(const uint32_t *v)
{
    return v[0] == INF ? 0 : v[1] == INF ? 1 : v[2] == INF ? 2 : v[3] == INF ? 3 : -1;
}

/* Is tet t in conflict with p? */
static int conflict(dt *d, uint32_t t, uint32_t p)
{
    const uint32_t *v = TV(d, t);
    int k = inf_pos(v), o;
    uint32_t u;
    if (k < 0)
        return insphere_sos(d, v, p) > 0;
    o = orient_sub(d, v, k, p);
    if (o != 0)
        return o > 0;
    /* p in the hull facet's plane: same answer as the finite tet under the facet, which
     * keeps it for when the search reaches it (on surface samples, often) */
    u = NB(d, t, k) >> 2;
    if (IN_CAV(d, u) || TESTED_IN(d, u))
        return 1;
    if (TESTED_OUT(d, u))
        return 0;
    if (insphere_sos(d, TV(d, u), p) > 0) {
        TN(d, u)[2] |= FLAG;
        return 1;
    }
    if (d->nxout < XOUT) {
        TN(d, u)[1] |= FLAG;
        d->xout[d->nxout++] = u;
    }
    return 0;
}

static svam_status grow(dt *d, size_t need)
{
    size_t nc = d->cap ? d->cap : 1024;
    uint32_t *a;
    while (nc < need)
        nc += nc / 2;
    if (nc > MAX_TETS)
        nc = MAX_TETS;
    if (need > nc)
        return svam__fail(d->ctx, SVAM_E_LIMIT, "delaunay: more than %u tetrahedra",
                          (unsigned)MAX_TETS);
    a = svam__realloc_array(d->ctx, d->tt, nc, 8 * sizeof *a);
    if (!a)
        return svam__nomem(d->ctx, "tetrahedra");
    d->tt = a;
    d->cap = nc;
    return SVAM_OK;
}

static svam_status hash_reserve(dt *d, size_t nfaces)
{
    size_t need = 64;
    while (need < 4 * nfaces)
        need *= 2;
    /* a small cavity after a huge one keeps to the start of the table (in cache); the
     * stamps of every slot stay valid, as each insertion has its own generation */
    if (need <= d->hcap) {
        d->hmask = need - 1;
        return SVAM_OK;
    }
    svam__free(d->ctx, d->hkey);
    svam__free(d->ctx, d->hval);
    svam__free(d->ctx, d->hstamp);
    d->hkey = svam__malloc_array(d->ctx, need, sizeof *d->hkey);
    d->hval = svam__malloc_array(d->ctx, need, sizeof *d->hval);
    d->hstamp = svam__calloc(d->ctx, need, sizeof *d->hstamp);
    d->hcap = need;
    d->hgen = 0;
    if (!d->hkey || !d->hval || !d->hstamp)
        return svam__nomem(d->ctx, "cavity hash");
    d->hmask = need - 1;
    return SVAM_OK;
}

/* Pair up new tet faces through their shared edge (a, b) (the third vertex is p). */
static void link_edge(dt *d, uint32_t a, uint32_t b, uint32_t packed)
{
    uint64_t key = a < b ? ((uint64_t)a << 32 | b) : ((uint64_t)b << 32 | a);
    size_t mask = d->hmask;
    size_t h = (size_t)((key * 0x9E3779B97F4A7C15ull) >> 32) & mask;
    for (;;) {
        if (d->hstamp[h] != d->hgen) {
            d->hstamp[h] = d->hgen;
            d->hkey[h] = key;
            d->hval[h] = packed;
            return;
        }
        if (d->hkey[h] == key) {
            uint32_t o = d->hval[h];
            TNP(d, packed) = o;
            TNP(d, o) = packed;
            d->hkey[h] = ~(uint64_t)0; /* used up: each edge links exactly two faces */
            return;
        }
        h = (h + 1) & mask;
    }
}

/* Give the vertices of the cavity boundary local numbers 1, 2, ... (0: the infinite
 * vertex) in bface.loc; 0 if there are KLOC or more. */
static int number_boundary(dt *d)
{
    uint32_t next = 1;
    size_t i;
    int k;
    if (++d->vgen == 1u << 24) {
        memset(d->vmark, 0, d->n * sizeof *d->vmark);
        d->vgen = 1;
    }
    for (i = 0; i < d->bnd.len; i++) {
        bface *b = &SVAM__VEC_AT(&d->bnd, bface, i);
        for (k = 0; k < 4; k++) {
            uint32_t v = b->v[k], m;
            if (v == INF || k == (int)b->f) {
                b->loc[k] = 0;
                continue;
            }
            m = d->vmark[v];
            if (m >> 8 != d->vgen) {
                if (next == KLOC)
                    return 0;
                m = d->vgen << 8 | next++;
                d->vmark[v] = m;
            }
            b->loc[k] = (unsigned char)(m & 255u);
        }
    }
    return 1;
}

/* For the new tet with p at position f, face j (!= f) holds p and two vertices at the
 * positions out[f][j] = (a, b), ordered so that (p, a, b) runs counter-clockwise seen
 * from outside the tet. The tet on the other side of that face sees it as (p, b, a):
 * every directed edge a→b of the cavity boundary belongs to exactly one new face. */
static const unsigned char edge_out[4][4][2] = {
    {{0, 0}, {3, 2}, {1, 3}, {2, 1}}, {{2, 3}, {0, 0}, {3, 0}, {0, 2}},
    {{3, 1}, {0, 3}, {0, 0}, {1, 0}}, {{1, 2}, {2, 0}, {0, 1}, {0, 0}}};

/* Link the faces of the new tets that hold p: each face writes its directed edge into
 * the table, then reads the reverse edge (no probing, no branches on the data). */
static void link_by_table(dt *d)
{
    const bface *b0 = (const bface *)d->bnd.data, *b;
    const bface *end = b0 + d->bnd.len;
    uint32_t j;
    for (b = b0; b < end; b++)
        for (j = 0; j < 4; j++)
            if (j != b->f) {
                const unsigned char *e = edge_out[b->f][j];
                d->etab[b->loc[e[0]] * KLOC + b->loc[e[1]]] = b->id << 2 | j;
            }
    for (b = b0; b < end; b++) {
        uint32_t rec[8];
        memcpy(rec, b->v, sizeof b->v);
        for (j = 0; j < 4; j++) {
            const unsigned char *e = edge_out[b->f][j];
            rec[4 + j] = j == b->f ? b->outer : d->etab[b->loc[e[1]] * KLOC + b->loc[e[0]]];
        }
        memcpy(TV(d, b->id), rec, sizeof rec);
    }
}

/* The same through the edge hash, for cavities of any size. */
static void link_by_hash(dt *d)
{
    size_t i;
    uint32_t j;
    d->hgen++;
    if (d->hgen == 0) {
        memset(d->hstamp, 0, d->hcap * sizeof *d->hstamp);
        d->hgen = 1;
    }
    for (i = 0; i < d->bnd.len; i++) {
        const bface *b = &SVAM__VEC_AT(&d->bnd, bface, i);
        for (j = 0; j < 4; j++)
            if (j != b->f) {
                const unsigned char *e = edge_out[b->f][j];
                link_edge(d, b->v[e[0]], b->v[e[1]], b->id << 2 | j);
            }
    }
}

static uint32_t rnd(dt *d)
{
    uint64_t x = d->rng;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    d->rng = x;
    return (uint32_t)(x >> 32);
}

/* Walk to a tet in conflict with p, or find the vertex p duplicates (*dup). */
static uint32_t locate(dt *d, uint32_t p, uint32_t *dup)
{
    uint32_t t = d->last, from = 4;
    const double *pp = pt(d, p);
    *dup = INF;
    {
        const uint32_t *v = TV(d, t);
        int k = inf_pos(v);
        if (k >= 0) {
            if (orient_sub(d, v, k, p) > 0)
                return t;
            from = NB(d, t, k);
            t = from >> 2;
            from &= 3;
        }
    }
    for (;;) {
        const uint32_t *v = TV(d, t);
        uint32_t r = rnd(d) & 3, i;
        int moved = 0;
        for (i = 0; i < 4; i++) {
            uint32_t f = (r + i) & 3;
            if (f == from)
                continue;
            if (orient_sub(d, v, (int)f, p) < 0) {
                uint32_t nb = NB(d, t, f);
                t = nb >> 2;
                from = nb & 3;
                if (inf_pos(TV(d, t)) >= 0)
                    return t;
                moved = 1;
                break;
            }
        }
        if (!moved)
            break;
    }
    {
        const uint32_t *v = TV(d, t);
        int i;
        for (i = 0; i < 4; i++) {
            const double *q = pt(d, v[i]);
            if (q[0] == pp[0] && q[1] == pp[1] && q[2] == pp[2]) {
                *dup = v[i];
                break;
            }
        }
    }
    return t;
}

static svam_status new_tet(dt *d, uint32_t *id)
{
    svam_status st;
    if (d->freel.len) {
        *id = SVAM__VEC_AT(&d->freel, uint32_t, --d->freel.len);
        return SVAM_OK;
    }
    if (d->nt == d->cap && (st = grow(d, d->nt + 1)) != SVAM_OK)
        return st;
    *id = (uint32_t)d->nt++;
    return SVAM_OK;
}

static svam_status insert(dt *d, uint32_t p, uint32_t *dup)
{
    svam_status st = SVAM_OK;
    uint32_t t0 = locate(d, p, dup), *cav;
    size_t i, ncav;
    void *slot;
    if (*dup != INF)
        return SVAM_OK;
    d->stack.len = 0;
    d->bnd.len = 0;
    if ((slot = push_slot(d->ctx, &d->stack, &st)) == NULL)
        return st;
    *(uint32_t *)slot = t0;
    TN(d, t0)[0] |= FLAG;
    /* BFS over the conflict region; the stack keeps every cavity tet (read by index) */
    for (i = 0; i < d->stack.len; i++) {
        uint32_t t = SVAM__VEC_AT(&d->stack, uint32_t, i), f;
        for (f = 0; f < 4; f++) {
            uint32_t nb = NB(d, t, f), u = nb >> 2;
            int in;
            if (IN_CAV(d, u))
                continue;
            if (TESTED_OUT(d, u)) {
                in = 0;
            } else if (TESTED_IN(d, u)) {
                in = 1;
                TN(d, u)[2] &= ~FLAG;
                TN(d, u)[0] |= FLAG;
            } else {
                in = conflict(d, u, p);
                TN(d, u)[in ? 0 : 1] |= FLAG;
            }
            if (in) {
                if ((slot = push_slot(d->ctx, &d->stack, &st)) == NULL)
                    return st;
                *(uint32_t *)slot = u;
            } else {
                bface *b = push_slot(d->ctx, &d->bnd, &st);
                if (!b)
                    return st;
                memcpy(b->v, TV(d, t), sizeof b->v);
                b->v[f] = p;
                b->f = f;
                b->outer = nb;
            }
        }
    }
    /* make sure every allocation succeeds before the structure is touched */
    ncav = d->stack.len;
    if ((st = hash_reserve(d, d->bnd.len)) != SVAM_OK)
        return st;
    if (d->freel.len + ncav > d->freel.cap &&
        (st = svam__vec_reserve(d->ctx, &d->freel, 2 * (d->freel.len + ncav))) != SVAM_OK)
        return st;
    if (d->bnd.len > ncav + d->freel.len &&
        d->nt + d->bnd.len > d->cap && (st = grow(d, d->nt + d->bnd.len)) != SVAM_OK)
        return st;
    for (i = 0; i < d->bnd.len; i++) {
        uint32_t u = SVAM__VEC_AT(&d->bnd, bface, i).outer >> 2;
        TN(d, u)[0] &= ~FLAG;
        TN(d, u)[1] &= ~FLAG;
    }
    for (i = 0; i < d->nxout; i++)
        TN(d, d->xout[i])[1] &= ~FLAG;
    d->nxout = 0;
    cav = (uint32_t *)d->stack.data;
    for (i = 0; i < ncav; i++) {
        TV(d, cav[i])[0] = DEAD;
        SVAM__VEC_AT(&d->freel, uint32_t, d->freel.len++) = cav[i];
    }
    for (i = 0; i < d->bnd.len; i++) {
        bface *b = &SVAM__VEC_AT(&d->bnd, bface, i);
        new_tet(d, &b->id); /* cannot fail: room reserved above */
        TNP(d, b->outer) = b->id << 2 | b->f;
    }
    if (number_boundary(d)) {
        link_by_table(d);
    } else {
        for (i = 0; i < d->bnd.len; i++) {
            const bface *b = &SVAM__VEC_AT(&d->bnd, bface, i);
            memcpy(TV(d, b->id), b->v, sizeof b->v);
            TN(d, b->id)[b->f] = b->outer;
        }
        link_by_hash(d);
    }
    d->last = SVAM__VEC_AT(&d->bnd, bface, d->bnd.len - 1).id;
    return SVAM_OK;
}

/* Four points in general position, as far apart as floating point suggests. */
static svam_status initial(dt *d, const uint32_t *order, size_t n, uint32_t q[4])
{
    const double *a = pt(d, order[0]);
    double best = 0;
    size_t i, ib = n, ic = n, id = n;
    for (i = 1; i < n; i++) {
        const double *b = pt(d, order[i]);
        double dx = b[0] - a[0], dy = b[1] - a[1], dz = b[2] - a[2];
        double l = dx * dx + dy * dy + dz * dz;
        if (l > best || (ib == n && (dx != 0 || dy != 0 || dz != 0))) {
            best = l;
            ib = i;
        }
    }
    if (ib == n)
        return svam__fail(d->ctx, SVAM_E_GEOMETRY, "delaunay: all %zu points coincide", n);
    best = -1;
    for (i = 1; i < n; i++) {
        const double *b = pt(d, order[ib]), *c = pt(d, order[i]);
        double x[3], l;
        svam__tri_cross(a, b, c, x);
        l = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
        if (l > best) {
            best = l;
            ic = i;
        }
    }
    best = -1;
    for (i = 1; i < n; i++) {
        const double *b = pt(d, order[ib]), *c = pt(d, order[ic]), *e = pt(d, order[i]);
        double o = fabs(svam_orient3d(a, b, c, e));
        if (o > best) {
            best = o;
            id = i;
        }
    }
    if (ic == n || id == n || best <= 0)
        return svam__fail(d->ctx, SVAM_E_GEOMETRY,
                          "delaunay: all %zu points are coplanar (no tetrahedron)", n);
    q[0] = order[0];
    q[1] = order[ib];
    q[2] = order[ic];
    q[3] = order[id];
    return SVAM_OK;
}

/* The first tetrahedron and the four infinite ones over its faces. */
static svam_status start(dt *d, uint32_t q[4])
{
    svam_status st = grow(d, 5);
    uint32_t f, i, j, g;
    if (st)
        return st;
    if (VOR_ORIENT(pt(d, q[0]), pt(d, q[1]), pt(d, q[2]), pt(d, q[3])) < 0) {
        uint32_t t = q[0];
        q[0] = q[1];
        q[1] = t;
    }
    memcpy(TV(d, 0), q, 4 * sizeof *q);
    for (f = 0; f < 4; f++) {
        uint32_t *v = TV(d, f + 1);
        memcpy(v, q, 4 * sizeof *q);
        v[f] = INF;
        /* odd permutation: the infinite tet lies on the other side of face f */
        i = (f + 1) & 3;
        j = (f + 2) & 3;
        {
            uint32_t t = v[i];
            v[i] = v[j];
            v[j] = t;
        }
    }
    d->nt = 5;
    /* brute-force adjacency among the 5 tets: faces with equal vertex sets */
    for (i = 0; i < 5; i++)
        for (f = 0; f < 4; f++)
            for (j = 0; j < 5; j++)
                for (g = 0; g < 4; g++) {
                    uint32_t a[3], b[3], na = 0, nb = 0, k, m, same = 0;
                    if (i == j)
                        continue;
                    for (k = 0; k < 4; k++) {
                        if (k != f) a[na++] = TV(d, i)[k];
                        if (k != g) b[nb++] = TV(d, j)[k];
                    }
                    for (k = 0; k < 3; k++)
                        for (m = 0; m < 3; m++)
                            same += a[k] == b[m];
                    if (same == 3)
                        TN(d, i)[f] = j << 2 | g;
                }
    d->last = 0;
    return SVAM_OK;
}

void svam_delaunay_options_init(svam_delaunay_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
}

void svam_delaunay_free(svam_ctx *ctx, svam_delaunay *d)
{
    if (!d)
        return;
    svam__free(ctx, d->V);
    svam__free(ctx, d->T);
    svam__free(ctx, d->N);
    svam__free(ctx, d->vmap);
    memset(d, 0, sizeof *d);
}

static void dt_free(dt *d)
{
    svam__free(d->ctx, d->tt);
    svam__free(d->ctx, d->X);
    svam__free(d->ctx, d->vmark);
    svam__free(d->ctx, d->etab);
    svam__free(d->ctx, d->hkey);
    svam__free(d->ctx, d->hval);
    svam__free(d->ctx, d->hstamp);
    svam__vec_free(d->ctx, &d->freel);
    svam__vec_free(d->ctx, &d->stack);
    svam__vec_free(d->ctx, &d->bnd);
}

/* Number vertices by first occurrence, compact the finite tets, translate neighbours. */
static svam_status finish(dt *d, const double *pts, const uint32_t *rep, svam_delaunay *out)
{
    svam_ctx *ctx = d->ctx;
    size_t n = d->n, i, nv = 0, nt = 0;
    uint32_t *id = svam__malloc_array(ctx, n, sizeof *id);
    uint32_t *tid = svam__malloc_array(ctx, d->nt ? d->nt : 1, sizeof *tid);
    if (!id || !tid) {
        svam__free(ctx, id);
        svam__free(ctx, tid);
        return svam__nomem(ctx, "delaunay output");
    }
    for (i = 0; i < n; i++)
        id[i] = INF;
    for (i = 0; i < n; i++)
        if (id[rep[i]] == INF)
            id[rep[i]] = (uint32_t)nv++;
    for (i = 0; i < d->nt; i++) {
        const uint32_t *v = TV(d, i);
        tid[i] = (v[0] == DEAD || inf_pos(v) >= 0) ? INF : (uint32_t)nt++;
    }
    out->V = svam__malloc_array(ctx, nv, 3 * sizeof *out->V);
    out->vmap = svam__malloc_array(ctx, n, sizeof *out->vmap);
    out->T = svam__malloc_array(ctx, nt, 4 * sizeof *out->T);
    if (!out->V || !out->T || !out->vmap) {
        svam__free(ctx, id);
        svam__free(ctx, tid);
        svam_delaunay_free(ctx, out);
        return svam__nomem(ctx, "delaunay output");
    }
    for (i = 0; i < n; i++)
        memcpy(out->V + 3 * (size_t)id[rep[i]], pts + 3 * (size_t)rep[i], 3 * sizeof(double));
    /* output numbers by insertion rank (one lookup a tet vertex), kept in vmap's room
     * until vmap is written */
    for (i = 0; i < n; i++)
        out->vmap[i] = id[d->orig[i]];
    /* one pass over the slots: the vertices to T, the neighbours compacted to the front of
     * the slot array in place, which becomes N (record t is written at 16·t bytes, below
     * the records i > t not yet read) */
    for (i = 0; i < d->nt; i++) {
        uint32_t t = tid[i], k, v[4], nb[4];
        if (t == INF)
            continue;
        for (k = 0; k < 4; k++) {
            v[k] = out->vmap[TV(d, i)[k]];
            nb[k] = tid[NB(d, i, k) >> 2]; /* INF reads as -1 */
        }
        memcpy(out->T + 4 * (size_t)t, v, sizeof v);
        memcpy(d->tt + 4 * (size_t)t, nb, sizeof nb);
    }
    for (i = 0; i < n; i++)
        out->vmap[i] = id[rep[i]];
    svam__free(ctx, id);
    svam__free(ctx, tid);
    out->N = svam__realloc_array(ctx, d->tt, nt ? nt : 1, 4 * sizeof *d->tt);
    if (!out->N) {
        svam_delaunay_free(ctx, out);
        return svam__nomem(ctx, "delaunay output");
    }
    d->tt = NULL;
    out->n = n;
    out->nv = nv;
    out->nt = nt;
    out->ndup = n - nv;
    return SVAM_OK;
}

/* The fixed-point images of the points (in d->X) at the scale of the largest coordinate:
 * when the points are on a grid, or samples of a surface mostly, all but a few of them
 * have one. No table (d->X = NULL) if none has. */
static svam_status fixed_images(dt *d)
{
    double m = 0, s;
    size_t i, nfix = 0;
    int k;
    for (i = 0; i < 3 * d->n; i++)
        if (fabs(d->P[i]) > m)
            m = fabs(d->P[i]);
    s = svam__fixed_scale(m);
    if (s == 0)
        return SVAM_OK;
    d->X = svam__malloc_array(d->ctx, d->n, 3 * sizeof *d->X);
    if (!d->X)
        return svam__nomem(d->ctx, "fixed-point points");
    for (i = 0; i < d->n; i++) {
        int64_t *x = d->X + 3 * i;
        for (k = 0; k < 3; k++)
            if (!svam__to_fixed(d->P[3 * i + k], s, &x[k]))
                break;
        if (k < 3)
            x[0] = NOFIX;
        else
            nfix++;
    }
    if (nfix == 0) {
        svam__free(d->ctx, d->X);
        d->X = NULL;
    }
    return SVAM_OK;
}

/* Vertices are numbered by insertion rank inside (memory locality); rep[i] is the input
 * point that input point i became (itself unless it duplicates an earlier-inserted one);
 * the perturbation ids are input indices. */
svam_status svam_delaunay3d(svam_ctx *ctx, const double *pts, size_t n,
                            const svam_delaunay_options *opt, svam_delaunay *out)
{
    dt d;
    svam_status st = SVAM_OK;
    uint32_t *order = NULL, *rep = NULL, *orig = NULL, q[4] = {0, 0, 0, 0};
    double *ps = NULL;
    size_t i;
    if (!ctx || !out)
        return SVAM_E_INVALID_ARG;
    memset(out, 0, sizeof *out);
    if (!pts && n)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "delaunay: NULL points");
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_delaunay_options"))
        return SVAM_E_INVALID_ARG;
    if (n > MAX_TETS / 8)
        return svam__fail(ctx, SVAM_E_LIMIT, "delaunay: %zu points is too many", n);
    for (i = 0; i < 3 * n; i++)
        if (!isfinite(pts[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "delaunay: point %zu has a non-finite coordinate", i / 3);
    if (n < 4)
        return svam__fail(ctx, SVAM_E_GEOMETRY,
                          "delaunay: %zu points, at least 4 are needed", n);
    memset(&d, 0, sizeof d);
    d.ctx = ctx;
    d.P = pts;
    d.n = n;
    d.rng = 0x2545F4914F6CDD1Dull;
    svam__vec_init(&d.freel, sizeof(uint32_t));
    svam__vec_init(&d.stack, sizeof(uint32_t));
    svam__vec_init(&d.bnd, sizeof(bface));
    order = svam__malloc_array(ctx, n, sizeof *order);
    rep = svam__malloc_array(ctx, n, sizeof *rep);
    orig = svam__malloc_array(ctx, n, sizeof *orig);
    ps = svam__malloc_array(ctx, n, 3 * sizeof *ps);
    if (!order || !rep || !orig || !ps) {
        st = svam__nomem(ctx, "delaunay order");
        goto done;
    }
    if (opt && opt->no_sort) {
        for (i = 0; i < n; i++)
            order[i] = (uint32_t)i;
    } else if ((st = svam__brio_order(ctx, pts, n, order)) != SVAM_OK) {
        goto done;
    }
    if ((st = initial(&d, order, n, q)) != SVAM_OK)
        goto done;
    /* renumber by insertion rank: the four first, then the BRIO order */
    {
        size_t r = 4;
        for (i = 0; i < n; i++)
            rep[i] = 0;
        for (i = 0; i < 4; i++) {
            orig[i] = q[i];
            rep[q[i]] = 1;
        }
        for (i = 0; i < n; i++)
            if (!rep[order[i]])
                orig[r++] = order[i];
        for (i = 0; i < n; i++)
            memcpy(ps + 3 * i, pts + 3 * (size_t)orig[i], 3 * sizeof *ps);
        d.P = ps;
        d.orig = orig;
        for (i = 0; i < 4; i++)
            q[i] = (uint32_t)i;
    }
    if ((st = fixed_images(&d)) != SVAM_OK)
        goto done;
    if ((st = start(&d, q)) != SVAM_OK)
        goto done;
    if ((st = grow(&d, 7 * n + 64)) != SVAM_OK)
        goto done;
    d.vmark = svam__calloc(ctx, n, sizeof *d.vmark);
    d.etab = svam__malloc_array(ctx, KLOC * KLOC, sizeof *d.etab);
    if (!d.vmark || !d.etab) {
        st = svam__nomem(ctx, "cavity boundary numbering");
        goto done;
    }
    /* order[] now holds, per rank, the rank of the vertex it became */
    for (i = 0; i < 4; i++)
        order[i] = (uint32_t)i;
    for (i = 4; i < n; i++) {
        uint32_t dup;
        if ((i & 0xFFFF) == 0xFFFF && (st = svam__progress(ctx, "delaunay", (double)i / (double)n)))
            goto done;
        if ((st = insert(&d, (uint32_t)i, &dup)) != SVAM_OK)
            goto done;
        order[i] = dup == INF ? (uint32_t)i : dup;
    }
    for (i = 0; i < n; i++)
        rep[orig[i]] = orig[order[i]];
    svam__free(ctx, ps);
    ps = NULL;
    svam__free(ctx, order);
    order = NULL;
    /* what only the insertions need goes before the output is allocated (peak memory) */
    svam__free(ctx, d.X);
    svam__free(ctx, d.vmark);
    d.X = NULL;
    d.vmark = NULL;
    st = finish(&d, pts, rep, out);
done:
    svam__free(ctx, order);
    svam__free(ctx, rep);
    svam__free(ctx, orig);
    svam__free(ctx, ps);
    dt_free(&d);
    return st;
}
