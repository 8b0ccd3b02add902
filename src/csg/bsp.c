/* csg/bsp.c — per-triangle BSP splitting: each triangle is cut by the planes of the
 * triangles that reach into it, in random order, into convex fragments whose vertices
 * are intersections of three integer planes (exact, cached coordinates).
 * Based on: per-face BSPs as in Nehring-Wirxel, Trettner & Kobbelt 2021 (localised here
 * by the triangle itself and random insertion order, Paterson & Yao 1990); plane-based
 * geometry (Bernstein & Fussell 2009). */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdlib.h>

/* ---- per-triangle BSP --------------------------------------------------------------- */

int64_t svam__csg_plane_at(const svam__plane *p, const int64_t *x)
{
    return (int64_t)p->a * x[0] + (int64_t)p->b * x[1] + (int64_t)p->c * x[2] + (int64_t)p->d;
}

void svam__csg_oriented(svam__plane *out, const svam__plane *pl, int32_t ref)
{
    *out = pl[ref >> 1];
    if (ref & 1) {
        out->a = -out->a;
        out->b = -out->b;
        out->c = -out->c;
        out->d = -out->d;
    }
}

const svam__hom *svam__csg_hom(csg_state *S, uint32_t vid)
{
    int32_t *slot;
    if (S->hslot.len < S->verts.len) {
        size_t old = S->hslot.len, i;
        if (svam__vec_push(S->ctx, &S->hslot, NULL, S->verts.len - old)) {
            S->oom = 1;
            svam__nomem(S->ctx, "csg exact cache");
            return NULL;
        }
        for (i = old; i < S->hslot.len; i++)
            SVAM__VEC_AT(&S->hslot, int32_t, i) = -1;
    }
    slot = &SVAM__VEC_AT(&S->hslot, int32_t, vid);
    if (*slot < 0) {
        svam__hom h;
        svam__vtx_exact(&SVAM__VEC_AT(&S->verts, svam__vtx, vid), (const svam__plane *)S->planes.data, &h);
        if (svam__vec_push(S->ctx, &S->hcache, &h, 1)) {
            S->oom = 1;
            svam__nomem(S->ctx, "csg exact cache");
            return NULL;
        }
        *slot = (int32_t)(S->hcache.len - 1);
    }
    return &SVAM__VEC_AT(&S->hcache, svam__hom, *slot);
}

int svam__csg_side(csg_state *S, uint32_t vid, const svam__plane *q)
{
    const svam__vtx *v = &SVAM__VEC_AT(&S->verts, svam__vtx, vid);
    int s = svam__side_filter(v, q);
    const svam__hom *h;
    if (s)
        return s;
    if (v->p[0] < 0) {
        /* an input grid point: |a x + b y + c z| < 3·2^51 and |d| < 2^53 fit in int64 */
        int64_t val = (int64_t)q->a * (int64_t)v->h[0] + (int64_t)q->b * (int64_t)v->h[1] +
                      (int64_t)q->c * (int64_t)v->h[2] + (int64_t)q->d;
        return (val > 0) - (val < 0);
    }
    h = svam__csg_hom(S, vid);
    return h ? svam__side_hom(h, q) : -2;
}

static svam_status new_vertex(csg_state *S, int32_t p, int32_t q, int32_t r, int32_t *id)
{
    svam__vtx v;
    if (!svam__vtx_make(&v, (const svam__plane *)S->planes.data, p, q, r))
        return svam__fail(S->ctx, SVAM_E_INTERNAL, "csg: parallel planes at a split");
    if (svam__vec_push(S->ctx, &S->verts, &v, 1) != SVAM_OK)
        return svam__nomem(S->ctx, "csg vertices");
    *id = (int32_t)(S->verts.len - 1);
    return SVAM_OK;
}

typedef struct bsp {
    svam__vec nodes; /* bnode */
    svam__vec polys; /* lpoly */
    svam__vec fe;    /* csg_fe */
    svam__vec stack; /* int32 */
    svam__vec sig;   /* int */
    svam__vec cross; /* int32 */
    svam__vec order; /* uint64 key<<32 | candidate */
} bsp;

typedef struct bnode {
    int32_t plane; /* split plane index, -1 for a leaf */
    int32_t neg, pos, poly;
} bnode;

typedef struct lpoly {
    uint32_t off, n;
} lpoly;

static svam_status push_leaf(csg_state *S, bsp *B, uint32_t off, uint32_t n, int32_t *node)
{
    lpoly lp;
    bnode nd;
    lp.off = off;
    lp.n = n;
    if (svam__vec_push(S->ctx, &B->polys, &lp, 1) != SVAM_OK)
        return svam__nomem(S->ctx, "csg bsp");
    nd.plane = -1;
    nd.neg = nd.pos = -1;
    nd.poly = (int32_t)(B->polys.len - 1);
    if (svam__vec_push(S->ctx, &B->nodes, &nd, 1) != SVAM_OK)
        return svam__nomem(S->ctx, "csg bsp");
    *node = (int32_t)(B->nodes.len - 1);
    return SVAM_OK;
}

/* Append one side (dir = +1: h >= 0 part, -1: h <= 0 part) of polygon P split by h. */
static svam_status split_side(csg_state *S, bsp *B, uint32_t off, uint32_t n, int32_t h,
                              int dir, uint32_t *noff, uint32_t *nn)
{
    const int *sg = (const int *)B->sig.data;
    const int32_t *cr = (const int32_t *)B->cross.data;
    uint32_t i, start = (uint32_t)B->fe.len;
    for (i = 0; i < n; i++) {
        uint32_t prev = (i + n - 1) % n;
        csg_fe in = SVAM__VEC_AT(&B->fe, csg_fe, off + i), o;
        if (!(dir * sg[prev] > 0 || dir * sg[i] > 0))
            continue;
        o.ref = in.ref;
        if (dir * sg[i] > 0) {
            o.vid = in.vid;
            if (svam__vec_push(S->ctx, &B->fe, &o, 1) != SVAM_OK)
                return svam__nomem(S->ctx, "csg bsp");
        } else {
            uint32_t a = (i + 1) % n, ap;
            o.vid = sg[i] == 0 ? in.vid : cr[i];
            if (svam__vec_push(S->ctx, &B->fe, &o, 1) != SVAM_OK)
                return svam__nomem(S->ctx, "csg bsp");
            while (!(dir * sg[(a + n - 1) % n] > 0 || dir * sg[a] > 0))
                a = (a + 1) % n;
            ap = (a + n - 1) % n;
            o.ref = 2 * h + (dir > 0 ? 1 : 0);
            o.vid = sg[ap] == 0 ? SVAM__VEC_AT(&B->fe, csg_fe, off + ap).vid : cr[a];
            if (svam__vec_push(S->ctx, &B->fe, &o, 1) != SVAM_OK)
                return svam__nomem(S->ctx, "csg bsp");
        }
    }
    *noff = start;
    *nn = (uint32_t)B->fe.len - start;
    return SVAM_OK;
}

/* Split leaf node nd by plane h if its polygon straddles h. */
/* Sign of q at a temporary vertex, computing its exact coordinates at most once. */
static int side_tmp(const svam__vtx *v, const svam__plane *pl, svam__hom *h, int *have,
                    const svam__plane *q)
{
    int s = svam__side_filter(v, q);
    if (s)
        return s;
    if (!*have) {
        svam__vtx_exact(v, pl, h);
        *have = 1;
    }
    return svam__side_hom(h, q);
}

/* Does the chord of polygon P on plane h meet the triangle bounded (inside <= 0) by the
 * oriented edge planes sedge[3] that lies on h? Exact; sig holds P's vertex signs. */
static int chord_meets(const csg_state *S, const bsp *B, lpoly P, int32_t sup, int32_t h,
                       const int32_t *sedge)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    const int *sg = (const int *)B->sig.data;
    svam__vtx c[5];
    svam__hom hc[5];
    int have[5] = {0, 0, 0, 0, 0};
    svam__plane E[3];
    int nc = 0, j, k;
    uint32_t i;
    for (i = 0; i < P.n && nc < 2; i++) {
        uint32_t prev = (i + P.n - 1) % P.n;
        const csg_fe *fe = (const csg_fe *)B->fe.data + P.off;
        if (sg[i] == 0)
            c[nc++] = SVAM__VEC_AT(&S->verts, svam__vtx, fe[i].vid);
        else if (sg[prev] * sg[i] < 0 && !svam__vtx_make(&c[nc++], pl, sup, fe[i].ref >> 1, h))
            return 1;
    }
    if (nc < 2)
        return 1;
    for (j = 0; j < 3; j++) {
        E[j] = pl[sedge[j] >> 1];
        if (sedge[j] & 1) {
            E[j].a = -E[j].a;
            E[j].b = -E[j].b;
            E[j].c = -E[j].c;
            E[j].d = -E[j].d;
        }
    }
    for (j = 0; j < 3; j++) {
        int s0 = side_tmp(&c[0], pl, &hc[0], &have[0], &E[j]);
        int s1 = side_tmp(&c[1], pl, &hc[1], &have[1], &E[j]);
        if (s0 > 0 && s1 > 0)
            return 0; /* the whole chord is outside one edge */
        if (s0 * s1 < 0 && !svam__vtx_make(&c[nc++], pl, sup, h, sedge[j] >> 1))
            return 1;
    }
    for (k = 0; k < nc; k++) {
        int in = 1;
        for (j = 0; j < 3 && in; j++)
            if (side_tmp(&c[k], pl, &hc[k], &have[k], &E[j]) > 0)
                in = 0;
        if (in)
            return 1;
    }
    return 0;
}

static svam_status split_leaf(csg_state *S, bsp *B, int32_t nd, int32_t sup, int32_t h,
                              const int32_t *sedge)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    lpoly P = SVAM__VEC_AT(&B->polys, lpoly, SVAM__VEC_AT(&B->nodes, bnode, nd).poly);
    uint32_t i, noff, nn, poff, pn;
    int npos = 0, nneg = 0;
    int32_t cneg = -1, cpos = -1;
    svam_status st;
    B->sig.len = 0;
    B->cross.len = 0;
    if (svam__vec_push(S->ctx, &B->sig, NULL, P.n) || svam__vec_push(S->ctx, &B->cross, NULL, P.n))
        return svam__nomem(S->ctx, "csg bsp");
    for (i = 0; i < P.n; i++) {
        int32_t vid = SVAM__VEC_AT(&B->fe, csg_fe, P.off + i).vid;
        int s = svam__csg_side(S, (uint32_t)vid, &pl[h]);
        if (s == -2)
            return SVAM_E_NOMEM;
        SVAM__VEC_AT(&B->sig, int, i) = s;
        npos += s > 0;
        nneg += s < 0;
    }
    if (!npos || !nneg)
        return SVAM_OK;
    if (sedge && !chord_meets(S, B, P, sup, h, sedge))
        return SVAM_OK; /* h crosses P but its triangle does not reach into P */
    for (i = 0; i < P.n; i++) {
        uint32_t prev = (i + P.n - 1) % P.n;
        int a = SVAM__VEC_AT(&B->sig, int, prev), b = SVAM__VEC_AT(&B->sig, int, i);
        if (a * b < 0) {
            int32_t ref = SVAM__VEC_AT(&B->fe, csg_fe, P.off + i).ref, id = -1;
            st = new_vertex(S, sup, ref >> 1, h, &id);
            if (st)
                return st;
            SVAM__VEC_AT(&B->cross, int32_t, i) = id;
        }
    }
    st = split_side(S, B, P.off, P.n, h, -1, &noff, &nn);
    if (!st)
        st = split_side(S, B, P.off, P.n, h, 1, &poff, &pn);
    if (!st)
        st = push_leaf(S, B, noff, nn, &cneg);
    if (!st)
        st = push_leaf(S, B, poff, pn, &cpos);
    if (st)
        return st;
    SVAM__VEC_AT(&B->nodes, bnode, nd).plane = h;
    SVAM__VEC_AT(&B->nodes, bnode, nd).neg = cneg;
    SVAM__VEC_AT(&B->nodes, bnode, nd).pos = cpos;
    SVAM__VEC_AT(&B->nodes, bnode, nd).poly = -1;
    return SVAM_OK;
}

/* Insert plane h, belonging to other-mesh triangle with corners q[3], into the BSP. */
static svam_status insert_plane(csg_state *S, bsp *B, int32_t sup, int32_t h,
                                const int64_t *const q[3], const int32_t *sedge)
{
    const svam__plane *pl;
    svam_status st;
    int32_t root = 0;
    B->stack.len = 0;
    if (svam__vec_push(S->ctx, &B->stack, &root, 1))
        return svam__nomem(S->ctx, "csg bsp");
    while (B->stack.len) {
        int32_t nd = SVAM__VEC_AT(&B->stack, int32_t, --B->stack.len);
        bnode N = SVAM__VEC_AT(&B->nodes, bnode, nd);
        if (N.plane < 0) {
            st = split_leaf(S, B, nd, sup, h, sedge);
            if (st)
                return st;
        } else {
            int gneg = 0, gpos = 0, j;
            pl = (const svam__plane *)S->planes.data;
            for (j = 0; j < 3; j++) {
                int64_t v = svam__csg_plane_at(&pl[N.plane], q[j]);
                gneg |= v < 0;
                gpos |= v > 0;
            }
            if (gneg && svam__vec_push(S->ctx, &B->stack, &N.neg, 1))
                return svam__nomem(S->ctx, "csg bsp");
            if (gpos && svam__vec_push(S->ctx, &B->stack, &N.pos, 1))
                return svam__nomem(S->ctx, "csg bsp");
        }
    }
    return SVAM_OK;
}

static uint64_t mix64(uint64_t x)
{
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    x ^= x >> 33;
    return x;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Fragments of triangle t of mesh mi, appended to S->frags. */
static svam_status process_triangle(csg_state *S, bsp *B, int mi, uint32_t t)
{
    csg_mesh *M = &S->m[mi];
    const uint32_t *cl = S->cand[mi] + S->coff[mi][t];
    const uint32_t *sl = S->scand[mi] + S->soff[mi][t];
    uint32_t nc = S->coff[mi][t + 1] - S->coff[mi][t], c, i;
    uint32_t ns = S->soff[mi][t + 1] - S->soff[mi][t];
    int32_t sup = M->sup[t], root;
    svam_status st;
    int j;
    if (sup < 0)
        return SVAM_OK;
    if (nc + ns == 0) {
        /* nothing reaches it: the whole triangle is one fragment, its edges implicit */
        csg_frag f;
        f.off = CSG_WHOLE;
        f.n = 3;
        f.tri = t;
        f.mesh = (uint8_t)mi;
        f.keep = 0;
        f.near_other = 0;
        if (S->frags.len < S->frags.cap) /* reserved */
            SVAM__VEC_AT(&S->frags, csg_frag, S->frags.len++) = f;
        else if (svam__vec_push(S->ctx, &S->frags, &f, 1))
            return svam__nomem(S->ctx, "csg fragments");
        return SVAM_OK;
    }
    B->nodes.len = B->polys.len = B->fe.len = B->order.len = 0;
    for (j = 0; j < 3; j++) {
        csg_fe f;
        f.ref = M->bnd[3 * t + j];
        f.vid = (int32_t)S->vmap[S->vbase[mi] + M->T[3 * t + j]];
        if (svam__vec_push(S->ctx, &B->fe, &f, 1))
            return svam__nomem(S->ctx, "csg bsp");
    }
    st = push_leaf(S, B, 0, 3, &root);
    if (st)
        return st;
    /* prune candidates exactly, then insert in a fixed pseudo-random order; candidates
       of the other mesh first in the list, then those of t's own mesh */
    for (c = 0; c < nc + ns; c++) {
        int om = c < nc ? 1 - mi : mi;
        uint32_t s = c < nc ? cl[c] : sl[c - nc];
        const csg_mesh *X = &S->m[om];
        const int64_t *q[3];
        const svam__plane *pl = (const svam__plane *)S->planes.data;
        uint64_t key;
        if (om == mi && s == t)
            continue;
        if (!svam__csg_reaches(S, mi, t, om, s))
            continue;
        for (j = 0; j < 3; j++)
            q[j] = X->P + 3 * X->T[3 * s + j];
        /* s entirely outside one of t's edge planes: it meets t at most on t's boundary */
        {
            int out = 0, e;
            for (e = 0; e < 3 && !out; e++) {
                svam__plane E;
                int allge = 1;
                svam__csg_oriented(&E, pl, M->bnd[3 * t + e]);
                for (j = 0; j < 3; j++)
                    if (svam__csg_plane_at(&E, q[j]) < 0)
                        allge = 0;
                out = allge;
            }
            if (out)
                continue;
        }
        key = (mix64(((uint64_t)s << 32) ^ t ^ ((uint64_t)mi << 63) ^ ((uint64_t)om << 62)) &
               ~0xffffffffULL) | s | ((uint64_t)om << 31);
        if (svam__vec_push(S->ctx, &B->order, &key, 1))
            return svam__nomem(S->ctx, "csg bsp");
    }
    if (B->order.len > 1)
        qsort(B->order.data, B->order.len, sizeof(uint64_t), cmp_u64);
    for (c = 0; c < B->order.len; c++) {
        uint64_t kc = SVAM__VEC_AT(&B->order, uint64_t, c);
        uint32_t s = (uint32_t)(kc & 0x7fffffffu);
        const csg_mesh *O = &S->m[(kc >> 31) & 1];
        const int64_t *q[3];
        const svam__plane *pl = (const svam__plane *)S->planes.data;
        int coplanar = 1;
        for (j = 0; j < 3; j++) {
            q[j] = O->P + 3 * O->T[3 * s + j];
            if (svam__csg_plane_at(&pl[sup], q[j]) != 0)
                coplanar = 0;
        }
        if (coplanar) {
            M->cop[t] = 1;
            for (j = 0; j < 3; j++) {
                st = insert_plane(S, B, sup, O->bnd[3 * s + j] >> 1, q, NULL);
                if (st)
                    return st;
            }
        } else {
            st = insert_plane(S, B, sup, O->sup[s], q, O->bnd + 3 * s);
            if (st)
                return st;
        }
    }
    /* leaves become fragments */
    for (i = 0; i < B->nodes.len; i++) {
        bnode N = SVAM__VEC_AT(&B->nodes, bnode, i);
        lpoly P;
        csg_frag f;
        if (N.plane >= 0)
            continue;
        P = SVAM__VEC_AT(&B->polys, lpoly, N.poly);
        f.off = (uint32_t)S->fes.len;
        f.n = P.n;
        f.tri = t;
        f.mesh = (uint8_t)mi;
        f.keep = 0;
        f.near_other = nc > 0;
        if (svam__vec_push(S->ctx, &S->fes, (const csg_fe *)B->fe.data + P.off, P.n) ||
            svam__vec_push(S->ctx, &S->frags, &f, 1))
            return svam__nomem(S->ctx, "csg fragments");
    }
    return SVAM_OK;
}

svam_status svam__csg_split_all(csg_state *S)
{
    bsp B;
    svam_status st = SVAM_OK;
    int mi;
    uint32_t t;
    memset(&B, 0, sizeof B);
    svam__vec_init(&B.nodes, sizeof(bnode));
    svam__vec_init(&B.polys, sizeof(lpoly));
    svam__vec_init(&B.fe, sizeof(csg_fe));
    svam__vec_init(&B.stack, sizeof(int32_t));
    svam__vec_init(&B.sig, sizeof(int));
    svam__vec_init(&B.cross, sizeof(int32_t));
    svam__vec_init(&B.order, sizeof(uint64_t));
    {
        /* one fragment per untouched triangle (its edges implicit), a few per candidate
           of a touched one: an estimate reserved at once saves the copies of growth */
        size_t nt = S->m[0].nt + S->m[1].nt;
        size_t nc = S->coff[0][S->m[0].nt] + S->soff[0][S->m[0].nt] + S->soff[1][S->m[1].nt];
        if (svam__vec_reserve(S->ctx, &S->frags, nt + 2 * nc) ||
            svam__vec_reserve(S->ctx, &S->fes, 8 * nc))
            st = svam__nomem(S->ctx, "csg fragments");
    }
    for (mi = 0; mi < 2 && !st; mi++) {
        S->ffirst[mi] = (uint32_t)S->frags.len;
        for (t = 0; t < S->m[mi].nt && !st; t++) {
            st = process_triangle(S, &B, mi, t);
            if (!st && (t & 0x3fff) == 0x3fff)
                st = svam__progress(S->ctx, "csg", 0.1 + 0.4 * (mi + (double)t / S->m[mi].nt) / 2);
        }
    }
    S->ffirst[2] = (uint32_t)S->frags.len;
    svam__vec_free(S->ctx, &B.nodes);
    svam__vec_free(S->ctx, &B.polys);
    svam__vec_free(S->ctx, &B.fe);
    svam__vec_free(S->ctx, &B.stack);
    svam__vec_free(S->ctx, &B.sig);
    svam__vec_free(S->ctx, &B.cross);
    svam__vec_free(S->ctx, &B.order);
    return st;
}
