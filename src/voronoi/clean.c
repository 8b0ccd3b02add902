/* voronoi/clean.c — removes the short edges of the Voronoi interface complex by
 * half-edge collapses that keep every cell a closed embedded 2-manifold.
 * Based on: half-edge collapse ordered by edge length (Hoppe 1996, progressive meshes);
 * the link condition for collapses on 2-manifolds (Dey, Edelsbrunner, Guha, Nekhayev
 * 1999, "Topology preserving edge contraction"), applied per cell surface; feature
 * preservation by vertex classification (Garland & Heckbert 1997 boundary constraints);
 * exact tests of svam/predicates.h for degeneracy and intersection. */
#include "svam/voronoi.h"
#include "svam/predicates.h"
#include "core/internal.h"
#include "geom/internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAX_PASSES 4
#define NEEDLE_DEG 15.0
/* decimation keeps edges shorter than this fraction of their distance to the components */
#define DECIMATE_RATIO 0.5
#define CLEAR_RATIO 0.7

typedef struct heap_item {
    double len;
    uint32_t u, v; /* u < v */
} heap_item;

typedef struct cl_state {
    svam_ctx *ctx;
    size_t nv, nt;
    const double *V;
    uint32_t *T;            /* #nt×3, updated in place */
    const int32_t *L;       /* #nt×2 labels */
    unsigned char *alive;   /* #nt */
    unsigned char *mask;    /* #nv box-plane mask */
    uint32_t *voff, *vlen, *vcap; /* vertex -> triangle lists in pool */
    svam__vec pool;         /* uint32 */
    uint32_t *stamp;        /* #nt scratch marks */
    uint32_t cur_stamp;
    double delta, cos_turn;
    double cand_len;        /* edges shorter than this are candidates in this pass */
    double cos_cur;         /* normal-turn bound of this pass */
    double cos_flat;        /* the bound of the decimation pass */
    int decimating;
    double *sdist;          /* #nv distance to the nearest component sample, or -1 */
    svam__bvh sbvh;         /* over the component samples (cells->sites, label >= 0) */
    const double *sites;
    uint32_t *site_idx;
    /* components */
    const svam_mesh *comp;
    uint32_t *cc, *ct;      /* component BVH box index -> component, triangle */
    svam__bvh cbvh;
    /* complex triangles, boxes only grow */
    svam__bvh tbvh;
    uint32_t *tpos, *tleaf, *parent;
    svam__vec heap;         /* heap_item */
    svam__vec sa, sb, chg;  /* uint32 scratch: star(a), star(b), changed triangles */
    svam__vec nbr;          /* uint32 scratch */
    double needle_len;      /* needle edges are collapsed up to this length */
    double cos_flip;        /* flips only where the surface turns less than this */
    size_t collapsed, removed_tris, flipped;
} cl_state;

static double dist(const double *p, const double *q)
{
    double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static int popcount6(unsigned m)
{
    int k, n = 0;
    for (k = 0; k < 6; k++)
        n += (m >> k) & 1u;
    return n;
}

static const double *VX(const cl_state *s, uint32_t v) { return s->V + 3 * (size_t)v; }

static int tri_has(const uint32_t *t, uint32_t v) { return t[0] == v || t[1] == v || t[2] == v; }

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
    it.len = dist(VX(s, u), VX(s, v));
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

static svam_status vlist_push(cl_state *s, uint32_t v, uint32_t t)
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
static svam_status star(cl_state *s, uint32_t v, svam__vec *out)
{
    uint32_t *l = (uint32_t *)s->pool.data + s->voff[v], i, n = 0;
    for (i = 0; i < s->vlen[v]; i++)
        if (s->alive[l[i]] && tri_has(s->T + 3 * (size_t)l[i], v))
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
        n += tri_has(s->T + 3 * (size_t)SVAM__VEC_AT(st, uint32_t, i), x);
    return n;
}

static int is_feature_edge(const cl_state *s, const svam__vec *star_a, uint32_t a, uint32_t x)
{
    return valence_in(s, star_a, x) >= 3 || popcount6(s->mask[a] & s->mask[x]) >= 2;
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
    *corner = ncells >= 4 || popcount6(s->mask[a]) >= 3 || n == 1 || n >= 3;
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
        if (tri_label_has(s, t, c) && tri_has(tv, b)) {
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
        if (!tri_label_has(s, t, c) || tri_has(tv, b))
            continue;
        for (k = 0; k < 3; k++) {
            uint32_t x = tv[k];
            int common = 0, is_apex = 0, m;
            if (x == a)
                continue;
            for (j = 0; j < sb->len && !common; j++) {
                uint32_t u = SVAM__VEC_AT(sb, uint32_t, j);
                common = tri_label_has(s, u, c) && tri_has(s->T + 3 * (size_t)u, x);
            }
            for (m = 0; m < nab; m++)
                is_apex |= apex[m] == x;
            if (common && !is_apex)
                return 0;
        }
    }
    return 1;
}

static void new_tri(const cl_state *s, uint32_t t, uint32_t a, uint32_t b, uint32_t out[3])
{
    int k;
    for (k = 0; k < 3; k++)
        out[k] = s->T[3 * (size_t)t + k] == a ? b : s->T[3 * (size_t)t + k];
}

static void normal(const double *p, const double *q, const double *r, double n[3])
{
    double u[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]};
    double v[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
}

static int same_set(const uint32_t *x, const uint32_t *y)
{
    return tri_has(y, x[0]) && tri_has(y, x[1]) && tri_has(y, x[2]);
}

static int geometry_ok(const cl_state *s, uint32_t a, uint32_t b)
{
    size_t i, j;
    for (i = 0; i < s->chg.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->chg, uint32_t, i), nt[3], ot[3];
        double n0[3], n1[3], d, l0, l1;
        new_tri(s, t, a, b, nt);
        memcpy(ot, s->T + 3 * (size_t)t, sizeof ot);
        if (svam__collinear3(VX(s, nt[0]), VX(s, nt[1]), VX(s, nt[2])))
            return 0;
        normal(VX(s, ot[0]), VX(s, ot[1]), VX(s, ot[2]), n0);
        normal(VX(s, nt[0]), VX(s, nt[1]), VX(s, nt[2]), n1);
        d = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
        l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
        l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
        if (!(d >= s->cos_cur * l0 * l1))
            return 0;
        for (j = 0; j < s->sb.len; j++) {
            uint32_t u = SVAM__VEC_AT(&s->sb, uint32_t, j);
            if (!tri_has(s->T + 3 * (size_t)u, a) && same_set(nt, s->T + 3 * (size_t)u))
                return 0;
        }
        for (j = 0; j < i; j++) {
            uint32_t mt[3];
            new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, j), a, b, mt);
            if (same_set(nt, mt))
                return 0;
        }
    }
    return 1;
}

/* Closed tetrahedron p0..p3 (non-degenerate) contains q? */
static int in_tet(const double *p0, const double *p1, const double *p2, const double *p3,
                  const double *q)
{
    int o = svam_orient3d_sign(p0, p1, p2, p3), s0, s1, s2, s3;
    if (o == 0)
        return 0;
    s0 = svam_orient3d_sign(q, p1, p2, p3) * o;
    s1 = svam_orient3d_sign(p0, q, p2, p3) * o;
    s2 = svam_orient3d_sign(p0, p1, q, p3) * o;
    s3 = svam_orient3d_sign(p0, p1, p2, q) * o;
    return s0 >= 0 && s1 >= 0 && s2 >= 0 && s3 >= 0;
}

static void box_of(const cl_state *s, const uint32_t *ids, int n, double box[6])
{
    int k, d;
    for (d = 0; d < 3; d++)
        box[d] = box[d + 3] = VX(s, ids[0])[d];
    for (k = 1; k < n; k++)
        for (d = 0; d < 3; d++) {
            double c = VX(s, ids[k])[d];
            box[d] = c < box[d] ? c : box[d];
            box[d + 3] = c > box[d + 3] ? c : box[d + 3];
        }
}

static int overlap(const double *a, const double *b)
{
    return a[0] <= b[3] && b[0] <= a[3] && a[1] <= b[4] && b[1] <= a[4] && a[2] <= b[5] &&
           b[2] <= a[5];
}

static int point_in_box(const double *p, const double *b)
{
    return p[0] >= b[0] && p[0] <= b[3] && p[1] >= b[1] && p[1] <= b[4] && p[2] >= b[2] &&
           p[2] <= b[5];
}

static void box_of_points(const double *const P[3], double box[6])
{
    int k, d;
    for (d = 0; d < 3; d++)
        box[d] = box[d + 3] = P[0][d];
    for (k = 1; k < 3; k++)
        for (d = 0; d < 3; d++) {
            box[d] = P[k][d] < box[d] ? P[k][d] : box[d];
            box[d + 3] = P[k][d] > box[d + 3] ? P[k][d] : box[d + 3];
        }
}

/* One changed triangle nt, swept through the tetrahedron tet; test[0..ntest) are the
 * faces of tet not known to be clear of the components (nt among them). */
typedef struct safety_q {
    cl_state *s;
    uint32_t nt[3];
    uint32_t tet[4];
    uint32_t test[3][3];
    int ntest;
    int refused;
    double tet_box[6];      /* box of tet: a point outside it is outside tet */
    double test_box[3][6];  /* boxes of the test faces (test_box[0]: nt's) */
} safety_q;

static svam_status comp_hit(void *user, uint32_t i)
{
    safety_q *q = (safety_q *)user;
    const cl_state *s = q->s;
    const svam_mesh *m = s->comp + s->cc[i];
    const uint32_t *ct = m->T + 3 * (size_t)s->ct[i];
    const double *C[3], *F[3];
    int k, j;
    double cb[6];
    for (k = 0; k < 3; k++)
        C[k] = m->V + 3 * (size_t)ct[k];
    box_of_points(C, cb);
    for (j = 0; j < q->ntest; j++) {
        if (!overlap(cb, q->test_box[j])) /* disjoint boxes: no exact test needed */
            continue;
        for (k = 0; k < 3; k++)
            F[k] = VX(s, q->test[j][k]);
        if (svam_tri_tri_intersect(C, F))
            goto refuse;
    }
    if (point_in_box(C[0], q->tet_box) &&
        in_tet(VX(s, q->tet[0]), VX(s, q->tet[1]), VX(s, q->tet[2]), VX(s, q->tet[3]), C[0]))
        goto refuse;
    return SVAM_OK;
refuse:
    q->refused = 1;
    return SVAM_E_GEOMETRY;
}

static svam_status complex_hit(void *user, uint32_t h)
{
    safety_q *q = (safety_q *)user;
    const cl_state *s = q->s;
    const uint32_t *hv = s->T + 3 * (size_t)h;
    const double *A[3], *B[3];
    uint64_t ia[3], ib[3];
    int k;
    if (!s->alive[h] || s->stamp[h] == s->cur_stamp)
        return SVAM_OK; /* the changed triangles: deleted or checked pairwise */
    double hb[6];
    for (k = 0; k < 3; k++) {
        A[k] = VX(s, q->nt[k]), ia[k] = q->nt[k];
        B[k] = VX(s, hv[k]), ib[k] = hv[k];
    }
    box_of_points(B, hb);
    if (overlap(hb, q->test_box[0]) && svam_tri_tri_improper(A, ia, B, ib))
        goto refuse;
    for (k = 0; k < 3; k++) {
        uint32_t p = hv[k];
        if (p != q->tet[0] && p != q->tet[1] && p != q->tet[2] && p != q->tet[3] &&
            point_in_box(B[k], q->tet_box) &&
            in_tet(VX(s, q->tet[0]), VX(s, q->tet[1]), VX(s, q->tet[2]), VX(s, q->tet[3]),
                   VX(s, p)))
            goto refuse;
    }
    return SVAM_OK;
refuse:
    q->refused = 1;
    return SVAM_E_GEOMETRY;
}

/* Run the component and complex queries of q; *ok = 0 when refused. */
static svam_status run_query(cl_state *s, safety_q *q, int *ok)
{
    svam_status st;
    int j;
    box_of(s, q->tet, 4, q->tet_box);
    for (j = 0; j < q->ntest; j++)
        box_of(s, q->test[j], 3, q->test_box[j]);
    q->s = s, q->refused = 0;
    st = svam__bvh_query(s->ctx, &s->cbvh, q->tet_box, comp_hit, q);
    if (!q->refused && st == SVAM_OK)
        st = svam__bvh_query(s->ctx, &s->tbvh, q->tet_box, complex_hit, q);
    *ok = !q->refused;
    if (st && !q->refused)
        return svam__fail(s->ctx, st, "clean: BVH deeper than expected");
    return SVAM_OK;
}

static int improper_ids(const cl_state *s, const uint32_t *x, const uint32_t *y)
{
    const double *A[3], *B[3];
    uint64_t ia[3], ib[3];
    int k;
    for (k = 0; k < 3; k++) {
        A[k] = VX(s, x[k]), ia[k] = x[k];
        B[k] = VX(s, y[k]), ib[k] = y[k];
    }
    return svam_tri_tri_improper(A, ia, B, ib);
}

/* *ok = 1 safe, 0 refused. */
static svam_status safety(cl_state *s, uint32_t a, uint32_t b, int *ok)
{
    size_t i, j;
    svam_status st;
    *ok = 0;
    for (i = 0; i < s->chg.len; i++) {
        safety_q q;
        int k, n = 0;
        uint32_t x = 0, y = 0;
        new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, i), a, b, q.nt);
        for (k = 0; k < 3; k++)
            if (q.nt[k] != b)
                (n++ == 0 ? (x = q.nt[k]) : (y = q.nt[k]));
        q.tet[0] = a, q.tet[1] = b, q.tet[2] = x, q.tet[3] = y;
        memcpy(q.test[0], q.nt, sizeof q.nt);
        q.test[1][0] = a, q.test[1][1] = b, q.test[1][2] = x;
        q.test[2][0] = a, q.test[2][1] = b, q.test[2][2] = y;
        q.ntest = 3;
        if ((st = run_query(s, &q, ok)) || !*ok)
            return st;
        *ok = 0;
        for (j = 0; j < i; j++) {
            uint32_t mt[3];
            new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, j), a, b, mt);
            if (improper_ids(s, q.nt, mt))
                return SVAM_OK;
        }
    }
    *ok = 1;
    return SVAM_OK;
}

/* Grow the BVH boxes of triangle t to contain its current geometry. */
static void bvh_grow(cl_state *s, uint32_t t)
{
    double nb[6];
    uint32_t pos = s->tpos[t], nd;
    double *bx = s->tbvh.box + 6 * (size_t)pos;
    box_of(s, s->T + 3 * (size_t)t, 3, nb);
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
        if (tri_has(s->T + 3 * (size_t)t, b))
            s->alive[t] = 0, s->removed_tris++;
    }
    for (i = 0; i < s->chg.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->chg, uint32_t, i), nt[3];
        new_tri(s, t, a, b, nt);
        memcpy(s->T + 3 * (size_t)t, nt, sizeof nt);
        if ((st = vlist_push(s, b, t)))
            return st;
        bvh_grow(s, t);
    }
    s->vlen[a] = 0;
    s->collapsed++;
    /* new candidate edges at b */
    if ((st = star(s, b, &s->sb)))
        return st;
    for (i = 0; i < s->sb.len; i++) {
        const uint32_t *tv = s->T + 3 * (size_t)SVAM__VEC_AT(&s->sb, uint32_t, i);
        int k;
        for (k = 0; k < 3; k++)
            if (tv[k] != b && dist(VX(s, b), VX(s, tv[k])) < s->cand_len &&
                (st = heap_push(s, b, tv[k])))
                return st;
    }
    return SVAM_OK;
}

static double box_dist2(const double *b, const double *p)
{
    double d2 = 0;
    int k;
    for (k = 0; k < 3; k++) {
        double e = p[k] < b[k] ? b[k] - p[k] : p[k] > b[k + 3] ? p[k] - b[k + 3] : 0;
        d2 += e * e;
    }
    return d2;
}

/* Distance from vertex v to the nearest component sample (cached): branch and bound
 * over the sample BVH, nearer child first. */
static double sample_dist(cl_state *s, uint32_t v)
{
    const svam__bvh *b = &s->sbvh;
    const double *p = VX(s, v);
    uint32_t stk[128];
    size_t n = 0;
    double best2 = HUGE_VAL;
    if (s->sdist[v] >= 0)
        return s->sdist[v];
    if (b->nnodes)
        stk[n++] = 0;
    while (n) {
        uint32_t nd = stk[--n], i;
        if (box_dist2(b->nbox + 6 * (size_t)nd, p) >= best2)
            continue;
        if (b->left[nd] == SVAM_NONE) {
            for (i = b->first[nd]; i < b->first[nd] + b->count[nd]; i++) {
                double d = dist(p, s->sites + 3 * (size_t)s->site_idx[b->perm[i]]);
                best2 = d * d < best2 ? d * d : best2;
            }
        } else if (n + 2 <= sizeof stk / sizeof stk[0]) {
            uint32_t l = b->left[nd], r = l + 1;
            if (box_dist2(b->nbox + 6 * (size_t)l, p) < box_dist2(b->nbox + 6 * (size_t)r, p))
                l = r, r = b->left[nd];
            stk[n++] = l, stk[n++] = r; /* the nearer one is popped first */
        }
    }
    s->sdist[v] = sqrt(best2);
    return s->sdist[v];
}

/* Distance from p to triangle abc (floating point; Ericson's region test). */
static double pt_tri_dist(const double *p, const double *a, const double *b, const double *c)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, den, v, w,
        q[3];
    int k;
    for (k = 0; k < 3; k++)
        ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k], bp[k] = p[k] - b[k],
        cp[k] = p[k] - c[k];
#define DOT(x, y) ((x)[0] * (y)[0] + (x)[1] * (y)[1] + (x)[2] * (y)[2])
    d1 = DOT(ab, ap), d2 = DOT(ac, ap), d3 = DOT(ab, bp), d4 = DOT(ac, bp), d5 = DOT(ab, cp),
    d6 = DOT(ac, cp);
#undef DOT
    if (d1 <= 0 && d2 <= 0)
        return dist(p, a);
    if (d3 >= 0 && d4 <= d3)
        return dist(p, b);
    if (d6 >= 0 && d5 <= d6)
        return dist(p, c);
    vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        v = d1 / (d1 - d3);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + v * ab[k];
        return dist(p, q);
    }
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        w = d2 / (d2 - d6);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + w * ac[k];
        return dist(p, q);
    }
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (k = 0; k < 3; k++)
            q[k] = b[k] + w * (c[k] - b[k]);
        return dist(p, q);
    }
    den = 1.0 / (va + vb + vc), v = vb * den, w = vc * den;
    for (k = 0; k < 3; k++)
        q[k] = a[k] + ab[k] * v + ac[k] * w;
    return dist(p, q);
}

typedef struct clear_q {
    const cl_state *s;
    const double *t[3];
    double need;
    int close;
} clear_q;

static svam_status clear_hit(void *user, uint32_t i)
{
    clear_q *q = (clear_q *)user;
    if (pt_tri_dist(q->s->sites + 3 * (size_t)q->s->site_idx[i], q->t[0], q->t[1], q->t[2]) <
        q->need) {
        q->close = 1;
        return SVAM_E_GEOMETRY;
    }
    return SVAM_OK;
}

/* The walls keep away from the components: triangle nt stays at least CLEAR_RATIO times
 * its vertices' sample distance from every sample. */
static int tri_clear(cl_state *s, const uint32_t *nt)
{
    clear_q q;
    double box[6], m = HUGE_VAL;
    int k;
    if (!s->sbvh.n)
        return 1;
    for (k = 0; k < 3; k++) {
        double d = sample_dist(s, nt[k]);
        m = d < m ? d : m;
        q.t[k] = VX(s, nt[k]);
    }
    q.s = s, q.need = CLEAR_RATIO * m, q.close = 0;
    box_of(s, nt, 3, box);
    for (k = 0; k < 3; k++)
        box[k] -= q.need, box[k + 3] += q.need;
    return svam__bvh_query(s->ctx, &s->sbvh, box, clear_hit, &q) == SVAM_OK && !q.close;
}

static int clearance_ok(cl_state *s, uint32_t a, uint32_t b)
{
    size_t i;
    for (i = 0; i < s->chg.len; i++) {
        uint32_t nt[3];
        new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, i), a, b, nt);
        if (!tri_clear(s, nt))
            return 0;
    }
    return 1;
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
        double l = dist(VX(s, a), VX(s, b)), da = sample_dist(s, a), db = sample_dist(s, b);
        if (l >= s->delta && !(l <= DECIMATE_RATIO * (da < db ? da : db)))
            return SVAM_OK;
    }
    if ((st = star(s, a, &s->sa)) || (st = star(s, b, &s->sb)))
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
        if (!tri_has(s->T + 3 * (size_t)t, b) && svam__vec_push(s->ctx, &s->chg, &t, 1))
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
    if (s->decimating && s->sbvh.n && !clearance_ok(s, a, b))
        return SVAM_OK;
    if ((st = safety(s, a, b, &ok)) || !ok)
        return st;
    *done = 1;
    return apply(s, a, b);
}

/* ---- edge flips ------------------------------------------------------------------------ */

/* Largest angle cosine of triangle p q r = cosine of its smallest angle. */
static double max_cos(const double *p, const double *q, const double *r)
{
    const double *P[3];
    double m = -1;
    int k, j;
    P[0] = p, P[1] = q, P[2] = r;
    for (k = 0; k < 3; k++) {
        const double *o = P[k], *x = P[(k + 1) % 3], *y = P[(k + 2) % 3];
        double d = 0, lx = 0, ly = 0, c;
        for (j = 0; j < 3; j++) {
            double u = x[j] - o[j], v = y[j] - o[j];
            d += u * v, lx += u * u, ly += v * v;
        }
        c = d / sqrt(lx * ly);
        m = c > m ? c : m;
    }
    return m;
}

static int turn_ok(const cl_state *s, const uint32_t *x, const uint32_t *y, double cos_lim)
{
    double n0[3], n1[3], d, l0, l1;
    normal(VX(s, x[0]), VX(s, x[1]), VX(s, x[2]), n0);
    normal(VX(s, y[0]), VX(s, y[1]), VX(s, y[2]), n1);
    d = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
    l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
    l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
    return d >= cos_lim * l0 * l1;
}

static uint32_t apex(const uint32_t *t, uint32_t u, uint32_t v)
{
    return t[0] != u && t[0] != v ? t[0] : t[1] != u && t[1] != v ? t[1] : t[2];
}

/* 1 if edge u -> v is directed so in triangle t */
static int directed(const uint32_t *t, uint32_t u, uint32_t v)
{
    int k;
    for (k = 0; k < 3; k++)
        if (t[k] == u && t[(k + 1) % 3] == v)
            return 1;
    return 0;
}

/* Flip the edge uv of the two triangles u v p, v u q (same cells) into u q p, q v p when
 * that raises the smallest angle, keeps the surface nearly flat and is safe. */
static svam_status try_flip(cl_state *s, uint32_t u, uint32_t v, int *done)
{
    uint32_t t1 = SVAM_NONE, t2 = SVAM_NONE, p, q, n1[3], n2[3], o1[3], o2[3];
    size_t i;
    int n = 0, ok;
    svam_status st;
    *done = 0;
    if (popcount6(s->mask[u] & s->mask[v]) >= 2)
        return SVAM_OK;
    if ((st = star(s, u, &s->sa)))
        return st;
    for (i = 0; i < s->sa.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->sa, uint32_t, i);
        if (tri_has(s->T + 3 * (size_t)t, v)) {
            if (++n > 2)
                return SVAM_OK;
            (n == 1 ? (t1 = t) : (t2 = t));
        }
    }
    if (n != 2 || s->L[2 * t1] != s->L[2 * t2] || s->L[2 * t1 + 1] != s->L[2 * t2 + 1])
        return SVAM_OK;
    if (!directed(s->T + 3 * (size_t)t1, u, v)) {
        uint32_t x = t1;
        t1 = t2, t2 = x;
    }
    if (!directed(s->T + 3 * (size_t)t1, u, v) || !directed(s->T + 3 * (size_t)t2, v, u))
        return SVAM_OK;
    memcpy(o1, s->T + 3 * (size_t)t1, sizeof o1);
    memcpy(o2, s->T + 3 * (size_t)t2, sizeof o2);
    p = apex(o1, u, v), q = apex(o2, u, v);
    if (p == q || !turn_ok(s, o1, o2, s->cos_flip))
        return SVAM_OK;
    n1[0] = u, n1[1] = q, n1[2] = p;
    n2[0] = q, n2[1] = v, n2[2] = p;
    if (svam__collinear3(VX(s, n1[0]), VX(s, n1[1]), VX(s, n1[2])) ||
        svam__collinear3(VX(s, n2[0]), VX(s, n2[1]), VX(s, n2[2])))
        return SVAM_OK;
    {
        double mo1 = max_cos(VX(s, o1[0]), VX(s, o1[1]), VX(s, o1[2]));
        double mo2 = max_cos(VX(s, o2[0]), VX(s, o2[1]), VX(s, o2[2]));
        double mn1 = max_cos(VX(s, n1[0]), VX(s, n1[1]), VX(s, n1[2]));
        double mn2 = max_cos(VX(s, n2[0]), VX(s, n2[1]), VX(s, n2[2]));
        double mo = mo1 > mo2 ? mo1 : mo2, mn = mn1 > mn2 ? mn1 : mn2;
        if (!(mn < mo - 1e-6))
            return SVAM_OK;
    }
    if (!turn_ok(s, n1, n2, s->cos_flip) || !turn_ok(s, n1, o1, s->cos_flip) ||
        !turn_ok(s, n1, o2, s->cos_flip) || !turn_ok(s, n2, o1, s->cos_flip) ||
        !turn_ok(s, n2, o2, s->cos_flip) || improper_ids(s, n1, n2) || !tri_clear(s, n1) ||
        !tri_clear(s, n2))
        return SVAM_OK;
    if ((st = star(s, p, &s->sb)))
        return st;
    for (i = 0; i < s->sb.len; i++)
        if (tri_has(s->T + 3 * (size_t)SVAM__VEC_AT(&s->sb, uint32_t, i), q))
            return SVAM_OK; /* pq is an edge already */
    if (++s->cur_stamp == 0) {
        memset(s->stamp, 0, s->nt * sizeof(uint32_t));
        s->cur_stamp = 1;
    }
    s->stamp[t1] = s->stamp[t2] = s->cur_stamp;
    for (i = 0; i < 2; i++) {
        safety_q sq;
        memcpy(sq.nt, i ? n2 : n1, sizeof sq.nt);
        sq.tet[0] = u, sq.tet[1] = v, sq.tet[2] = p, sq.tet[3] = q;
        memcpy(sq.test[0], sq.nt, sizeof sq.nt);
        sq.ntest = 1;
        if ((st = run_query(s, &sq, &ok)) || !ok)
            return st;
    }
    memcpy(s->T + 3 * (size_t)t1, n1, sizeof n1);
    memcpy(s->T + 3 * (size_t)t2, n2, sizeof n2);
    if ((st = vlist_push(s, q, t1)) || (st = vlist_push(s, p, t2)))
        return st;
    bvh_grow(s, t1), bvh_grow(s, t2);
    s->flipped++;
    *done = 1;
    return SVAM_OK;
}

static svam_status flip_passes(cl_state *s)
{
    int pass;
    svam_status st;
    for (pass = 0; pass < 3 * MAX_PASSES; pass++) {
        size_t before = s->flipped, t;
        for (t = 0; t < s->nt; t++) {
            int k;
            for (k = 0; k < 3 && s->alive[t]; k++) {
                uint32_t u = s->T[3 * t + k], v = s->T[3 * t + (k + 1) % 3];
                int done;
                if (u < v && (st = try_flip(s, u, v, &done)))
                    return st;
            }
        }
        if (s->flipped == before)
            break;
    }
    return SVAM_OK;
}

/* ---- setup ---------------------------------------------------------------------------- */

static svam_status build_components(cl_state *s, const svam_mesh *comp, size_t ncomp)
{
    size_t c, t, n = 0, i = 0;
    double *boxes;
    svam_status st;
    for (c = 0; c < ncomp; c++)
        n += comp[c].nt;
    if (n > UINT32_MAX)
        return svam__fail(s->ctx, SVAM_E_LIMIT, "clean: too many component triangles");
    boxes = (double *)svam__malloc_array(s->ctx, n ? n : 1, 6 * sizeof(double));
    s->cc = (uint32_t *)svam__malloc_array(s->ctx, n ? n : 1, sizeof(uint32_t));
    s->ct = (uint32_t *)svam__malloc_array(s->ctx, n ? n : 1, sizeof(uint32_t));
    if (!boxes || !s->cc || !s->ct) {
        svam__free(s->ctx, boxes);
        return svam__nomem(s->ctx, "clean component boxes");
    }
    for (c = 0; c < ncomp; c++)
        for (t = 0; t < comp[c].nt; t++, i++) {
            svam__tri_box(comp + c, t, boxes + 6 * i);
            s->cc[i] = (uint32_t)c, s->ct[i] = (uint32_t)t;
        }
    st = svam__bvh_build(s->ctx, boxes, n, &s->cbvh);
    svam__free(s->ctx, boxes);
    return st;
}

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
        box_of(s, s->T + 3 * t, 3, boxes + 6 * t);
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
            if ((st = vlist_push(s, s->T[3 * t + k], (uint32_t)t)))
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
            if (u < v && dist(VX(s, u), VX(s, v)) < s->cand_len && (st = heap_push(s, u, v)))
                return st;
            if (u > v && dist(VX(s, u), VX(s, v)) < s->cand_len && (st = heap_push(s, v, u)))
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
        if (!s->alive[t] || !(max_cos(VX(s, tv[0]), VX(s, tv[1]), VX(s, tv[2])) > lim))
            continue;
        for (k = 0; k < 3; k++)
            if (dist(VX(s, tv[k]), VX(s, tv[(k + 1) % 3])) < s->needle_len &&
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
    for (pass = 0; pass < MAX_PASSES; pass++) {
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
            if (popcount6(s->mask[it.v]) > popcount6(s->mask[it.u]))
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
    svam__free(ctx, s->cc), svam__free(ctx, s->ct), svam__free(ctx, s->tpos);
    svam__free(ctx, s->tleaf), svam__free(ctx, s->parent);
    svam__bvh_free(ctx, &s->cbvh), svam__bvh_free(ctx, &s->tbvh), svam__bvh_free(ctx, &s->sbvh);
    svam__free(ctx, s->sdist), svam__free(ctx, s->site_idx);
    svam__vec_free(ctx, &s->pool), svam__vec_free(ctx, &s->heap);
    svam__vec_free(ctx, &s->sa), svam__vec_free(ctx, &s->sb);
    svam__vec_free(ctx, &s->chg), svam__vec_free(ctx, &s->nbr);
}

/* ---- edge statistics ------------------------------------------------------------------ */

static int cmp_u64(const void *x, const void *y)
{
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

/* Smallest edge length and the number of distinct edges shorter than delta. */
static svam_status edge_stats(svam_ctx *ctx, const double *V, const uint32_t *T, size_t nt,
                              double delta, double *min_len, size_t *nshort)
{
    svam__vec sh;
    size_t t, i, n = 0;
    int k;
    double m = HUGE_VAL;
    svam__vec_init(&sh, sizeof(uint64_t));
    for (t = 0; t < nt; t++)
        for (k = 0; k < 3; k++) {
            uint32_t u = T[3 * t + k], v = T[3 * t + (k + 1) % 3];
            double l = dist(V + 3 * (size_t)u, V + 3 * (size_t)v);
            m = l < m ? l : m;
            if (l < delta) {
                uint64_t key = u < v ? ((uint64_t)u << 32 | v) : ((uint64_t)v << 32 | u);
                if (svam__vec_push(ctx, &sh, &key, 1)) {
                    svam__vec_free(ctx, &sh);
                    return svam__nomem(ctx, "clean edge statistics");
                }
            }
        }
    if (sh.len)
        qsort(sh.data, sh.len, sizeof(uint64_t), cmp_u64);
    for (i = 0; i < sh.len; i++)
        n += i == 0 || SVAM__VEC_AT(&sh, uint64_t, i) != SVAM__VEC_AT(&sh, uint64_t, i - 1);
    svam__vec_free(ctx, &sh);
    *min_len = m;
    *nshort = n;
    return SVAM_OK;
}

/* ---- compaction and the cell lists --------------------------------------------------- */

typedef struct cl_out {
    double *V;
    uint32_t *T;
    int32_t *label;
    uint32_t *cell_first, *cell_tris;
    unsigned char *cell_flip;
    double *cell_volume;
    size_t nv, nt;
} cl_out;

static void out_free(svam_ctx *ctx, cl_out *o)
{
    svam__free(ctx, o->V), svam__free(ctx, o->T), svam__free(ctx, o->label);
    svam__free(ctx, o->cell_first), svam__free(ctx, o->cell_tris);
    svam__free(ctx, o->cell_flip), svam__free(ctx, o->cell_volume);
    memset(o, 0, sizeof *o);
}

static svam_status build_cells(svam_ctx *ctx, size_t ncomp, cl_out *o)
{
    size_t t, c, n = 0;
    o->cell_first = (uint32_t *)svam__calloc(ctx, ncomp + 1, sizeof(uint32_t));
    o->cell_tris = (uint32_t *)svam__malloc_array(ctx, 2 * o->nt + 1, sizeof(uint32_t));
    o->cell_flip = (unsigned char *)svam__malloc(ctx, 2 * o->nt + 1);
    o->cell_volume = (double *)svam__calloc(ctx, ncomp ? ncomp : 1, sizeof(double));
    if (!o->cell_first || !o->cell_tris || !o->cell_flip || !o->cell_volume)
        return svam__nomem(ctx, "clean cell lists");
    for (c = 0; c < ncomp; c++) {
        svam__xsum xs;
        svam__xsum_init(&xs);
        o->cell_first[c] = (uint32_t)n;
        for (t = 0; t < o->nt; t++) {
            int k;
            for (k = 0; k < 2; k++)
                if (o->label[2 * t + k] == (int32_t)c) {
                    const double *p = o->V + 3 * (size_t)o->T[3 * t],
                                 *q = o->V + 3 * (size_t)o->T[3 * t + 1],
                                 *r = o->V + 3 * (size_t)o->T[3 * t + 2];
                    o->cell_tris[n] = (uint32_t)t;
                    o->cell_flip[n++] = (unsigned char)k;
                    if (k)
                        svam__xsum_add_det(&xs, p, r, q);
                    else
                        svam__xsum_add_det(&xs, p, q, r);
                }
        }
        o->cell_volume[c] = svam__xsum_round(&xs) / 6.0;
    }
    o->cell_first[ncomp] = (uint32_t)n;
    return SVAM_OK;
}

static svam_status compact(cl_state *s, size_t ncomp, cl_out *o)
{
    uint32_t *map = (uint32_t *)svam__malloc_array(s->ctx, s->nv ? s->nv : 1, sizeof(uint32_t));
    size_t t, v, nt = 0, nv = 0;
    int k;
    svam_status st;
    memset(o, 0, sizeof *o);
    if (!map)
        return svam__nomem(s->ctx, "clean compaction");
    for (v = 0; v < s->nv; v++)
        map[v] = SVAM_NONE;
    for (t = 0; t < s->nt; t++)
        if (s->alive[t]) {
            nt++;
            for (k = 0; k < 3; k++)
                map[s->T[3 * t + k]] = 0;
        }
    for (v = 0; v < s->nv; v++)
        if (map[v] == 0)
            map[v] = (uint32_t)nv++;
    o->V = (double *)svam__malloc_array(s->ctx, nv ? nv : 1, 3 * sizeof(double));
    o->T = (uint32_t *)svam__malloc_array(s->ctx, nt ? nt : 1, 3 * sizeof(uint32_t));
    o->label = (int32_t *)svam__malloc_array(s->ctx, nt ? nt : 1, 2 * sizeof(int32_t));
    if (!o->V || !o->T || !o->label) {
        svam__free(s->ctx, map);
        return svam__nomem(s->ctx, "clean compaction");
    }
    for (v = 0; v < s->nv; v++)
        if (map[v] != SVAM_NONE)
            memcpy(o->V + 3 * (size_t)map[v], s->V + 3 * v, 3 * sizeof(double));
    o->nv = nv;
    for (t = 0, nt = 0; t < s->nt; t++)
        if (s->alive[t]) {
            for (k = 0; k < 3; k++)
                o->T[3 * nt + k] = map[s->T[3 * t + k]];
            o->label[2 * nt] = s->L[2 * t], o->label[2 * nt + 1] = s->L[2 * t + 1];
            nt++;
        }
    o->nt = nt;
    svam__free(s->ctx, map);
    st = build_cells(s->ctx, ncomp, o);
    return st;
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
    st = edge_stats(ctx, cells->V, cells->T, cells->nt, s.delta, &before_min, &nshort);
    if (!st)
        st = build_adjacency(&s);
    if (!st)
        set_masks(&s, cells->box), st = build_components(&s, components, ncomp);
    if (!st)
        st = build_complex(&s);
    if (!st && cells->sites && cells->nsites)
        st = build_sites(&s, cells);
    if (!st)
        st = run_passes(&s, 0);
    if (!st)
        st = flip_passes(&s);
    if (!st)
        st = run_passes(&s, 1);
    if (!st)
        st = flip_passes(&s);
    if (!st)
        st = run_passes(&s, 2);
    if (!st)
        st = flip_passes(&s);
    if (!st)
        st = run_passes(&s, 0);
    if (!st)
        st = compact(&s, ncomp, &out);
    if (!st)
        st = edge_stats(ctx, out.V, out.T, out.nt, s.delta, &after_min, &nshort);
    state_free(&s);
    svam__free(ctx, s.T);
    if (st) {
        out_free(ctx, &out);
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
