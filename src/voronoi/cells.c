/* voronoi/cells.c — the interface complex of a labelled Delaunay tetrahedralization: for
 * each component the union of its samples' Voronoi cells clipped to the bounding box,
 * built combinatorially from the Delaunay so that neighbouring cells share their facets
 * exactly; then welded, listed per cell and checked closed, oriented and filling the box.
 * The sampling, the box and the retries are cells_driver.c's; the exact checks against
 * the component surfaces are cells_check.c's.
 * Based on: Voronoi/Delaunay duality (Aurenhammer 1991); Sutherland & Hodgman 1974
 * (convex polygon clipping); symbolic identification of constructed vertices as in
 * Attene's / Cherchi et al.'s exact mesh Booleans (a vertex is named by what defines it). */
#include "voronoi/internal.h"
#include <math.h>
#include <string.h>

#define NONE 0xFFFFFFFFu

/* Edge identities (what line a polygon edge lies on). */
enum { EK_VE = 0, EK_FP = 1, EK_BE = 2 };
/* Vertex key types. */
enum { VK_VEP = 1, VK_FBE = 2, VK_CORNER = 3 };

typedef struct pv {
    uint32_t v;      /* output vertex */
    uint32_t a, b;   /* VE: Voronoi vertex classes a < b; FP: sites a < b */
    uint8_t kind;    /* edge from this vertex to the next */
    uint8_t code;    /* FP: box plane; BE: box edge (plane j * 6 + plane k, j < k) */
} pv;

typedef struct face {
    uint32_t first, len;
    int32_t other;   /* >= 0: the other site of the facet; < 0: cap on plane -1-other */
} face;

typedef struct seg {
    uint32_t from, to;
    pv id;           /* id.v unused; the line of the segment */
} seg;

typedef struct cx {
    svam_ctx *ctx;
    const svam_delaunay *d;
    const int32_t *vlab;  /* #nv site labels (-1: sentinel) */
    uint32_t *inc;        /* #nv one tet of each vertex */
    uint32_t *cls;        /* #nt Voronoi vertex class (root tet) of each tet */
    double *cc;           /* #nt×3 circumcentre (valid at roots) */
    unsigned char *oc;    /* #nt outcode of roots */
    uint32_t *cvid;       /* #nt output vertex of a root, or NONE */
    uint32_t *tstamp, *vstamp;
    double lo[3], hi[3];
    svam__vec V;          /* double[3] */
    svam__vec voc;        /* unsigned char outcode of each output vertex */
    svam__vec T;          /* uint32[3] */
    svam__vec L;          /* int32[2] */
    /* vertex hash: key (hi, lo) -> vertex */
    uint64_t *hk1, *hk2;
    uint32_t *hv;
    size_t hcap, hlen;
    /* per-cell work */
    svam__vec star, nbr, ring, fa, fb, pa, pb, segs, poly;
    double *pairmin;      /* #ncomp×ncomp smallest site distance, or NULL */
    size_t ncomp;
} cx;

static double plane_val(const cx *c, int k) { return (k & 1) ? c->hi[k >> 1] : c->lo[k >> 1]; }

static unsigned char outcode(const cx *c, const double *p)
{
    unsigned char o = 0;
    int a;
    for (a = 0; a < 3; a++) {
        if (p[a] < c->lo[a]) o |= (unsigned char)(1u << (2 * a));
        if (p[a] > c->hi[a]) o |= (unsigned char)(1u << (2 * a + 1));
    }
    return o;
}

static svam_status add_vertex(cx *c, const double *p, uint32_t *id)
{
    unsigned char o = outcode(c, p);
    svam_status st;
    if (c->V.len >= 0xFFFFFFF0u)
        return svam__fail(c->ctx, SVAM_E_LIMIT, "cells: too many vertices");
    if ((st = svam__vec_push(c->ctx, &c->V, p, 1)) != SVAM_OK ||
        (st = svam__vec_push(c->ctx, &c->voc, &o, 1)) != SVAM_OK)
        return st;
    *id = (uint32_t)(c->V.len - 1);
    return SVAM_OK;
}

static size_t hslot(uint64_t k1, uint64_t k2, size_t mask)
{
    uint64_t h = k1 * 0x9E3779B97F4A7C15ull ^ (k2 + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full;
    return (size_t)(h ^ (h >> 29)) & mask;
}

static svam_status hash_grow(cx *c)
{
    size_t nc = c->hcap ? 2 * c->hcap : 1024, i;
    uint64_t *k1 = svam__malloc_array(c->ctx, nc, sizeof *k1);
    uint64_t *k2 = svam__malloc_array(c->ctx, nc, sizeof *k2);
    uint32_t *v = svam__malloc_array(c->ctx, nc, sizeof *v);
    if (!k1 || !k2 || !v) {
        svam__free(c->ctx, k1);
        svam__free(c->ctx, k2);
        svam__free(c->ctx, v);
        return svam__nomem(c->ctx, "cell vertex table");
    }
    for (i = 0; i < nc; i++)
        v[i] = NONE;
    for (i = 0; i < c->hcap; i++)
        if (c->hv[i] != NONE) {
            size_t h = hslot(c->hk1[i], c->hk2[i], nc - 1);
            while (v[h] != NONE)
                h = (h + 1) & (nc - 1);
            k1[h] = c->hk1[i];
            k2[h] = c->hk2[i];
            v[h] = c->hv[i];
        }
    svam__free(c->ctx, c->hk1);
    svam__free(c->ctx, c->hk2);
    svam__free(c->ctx, c->hv);
    c->hk1 = k1;
    c->hk2 = k2;
    c->hv = v;
    c->hcap = nc;
    return SVAM_OK;
}

/* Find the vertex named (k1, k2), or create it at p (computed by the caller only when
 * needed: *found tells). Returns the slot through *slot for a later set. */
static svam_status hash_find(cx *c, uint64_t k1, uint64_t k2, uint32_t *id, size_t *slot)
{
    size_t h;
    svam_status st;
    if (2 * (c->hlen + 1) > c->hcap && (st = hash_grow(c)) != SVAM_OK)
        return st;
    h = hslot(k1, k2, c->hcap - 1);
    while (c->hv[h] != NONE) {
        if (c->hk1[h] == k1 && c->hk2[h] == k2) {
            *id = c->hv[h];
            return SVAM_OK;
        }
        h = (h + 1) & (c->hcap - 1);
    }
    *id = NONE;
    *slot = h;
    return SVAM_OK;
}

static const double *cvx(const cx *c, uint32_t cls) { return c->cc + 3 * (size_t)cls; }

static const double *site(const cx *c, uint32_t s) { return c->d->V + 3 * (size_t)s; }

/* Output vertex of a Voronoi vertex class. */
static svam_status class_vertex(cx *c, uint32_t cls, uint32_t *id)
{
    svam_status st;
    if (c->cvid[cls] != NONE) {
        *id = c->cvid[cls];
        return SVAM_OK;
    }
    if ((st = add_vertex(c, cvx(c, cls), id)) != SVAM_OK)
        return st;
    c->cvid[cls] = *id;
    return SVAM_OK;
}

/* The point where the line of edge e meets box plane k (between output vertices v0, v1).
 * Named by the line and the plane, so every face through it gets the same vertex. */
static svam_status crossing(cx *c, const pv *e, uint32_t v0, uint32_t v1, int k, uint32_t *id)
{
    uint64_t k1, k2;
    size_t slot = 0;
    double p[3];
    int ax = k >> 1, a;
    svam_status st;
    const double *q0 = &SVAM__VEC_AT(&c->V, double, 3 * (size_t)v0);
    const double *q1 = &SVAM__VEC_AT(&c->V, double, 3 * (size_t)v1);
    if (e->kind == EK_VE) {
        k1 = (uint64_t)VK_VEP << 40 | (uint64_t)k;
        k2 = (uint64_t)e->a << 32 | e->b;
    } else if (e->kind == EK_FP) {
        int j = e->code, lo = j < k ? j : k, hi = j < k ? k : j;
        k1 = (uint64_t)VK_FBE << 40 | (uint64_t)(lo * 6 + hi);
        k2 = (uint64_t)e->a << 32 | e->b;
    } else {
        int j = e->code / 6, m = e->code % 6, corner = 0, pl[3];
        pl[0] = j;
        pl[1] = m;
        pl[2] = k;
        for (a = 0; a < 3; a++)
            corner |= (pl[a] & 1) << (pl[a] >> 1);
        k1 = (uint64_t)VK_CORNER << 40 | (uint64_t)corner;
        k2 = 0;
    }
    if ((st = hash_find(c, k1, k2, id, &slot)) != SVAM_OK || *id != NONE)
        return st;
    if (e->kind == EK_VE) {
        const double *A = cvx(c, e->a), *B = cvx(c, e->b);
        double X = plane_val(c, k), den = B[ax] - A[ax], t = den != 0 ? (X - A[ax]) / den : 0.5;
        if (!(t >= 0)) t = 0;
        if (t > 1) t = 1;
        for (a = 0; a < 3; a++)
            p[a] = A[a] + (B[a] - A[a]) * t;
        p[ax] = X;
    } else if (e->kind == EK_FP) {
        /* on the box edge (planes j and k) and on the bisector plane of sites a, b */
        const double *S = site(c, e->a), *U = site(c, e->b);
        int j = e->code, aj = j >> 1, f = 3 - aj - ax;
        double n[3], m[3], r;
        for (a = 0; a < 3; a++) {
            n[a] = U[a] - S[a];
            m[a] = 0.5 * (U[a] + S[a]);
        }
        p[aj] = plane_val(c, j);
        p[ax] = plane_val(c, k);
        r = n[f] != 0 ? m[f] - ((p[aj] - m[aj]) * n[aj] + (p[ax] - m[ax]) * n[ax]) / n[f]
                      : 0.5 * (q0[f] + q1[f]);
        {
            double mn = q0[f] < q1[f] ? q0[f] : q1[f], mx = q0[f] < q1[f] ? q1[f] : q0[f];
            if (!(r >= mn)) r = mn;
            if (r > mx) r = mx;
        }
        p[f] = r;
    } else {
        int j = e->code / 6, m = e->code % 6;
        for (a = 0; a < 3; a++)
            p[a] = q0[a];
        p[j >> 1] = plane_val(c, j);
        p[m >> 1] = plane_val(c, m);
        p[ax] = plane_val(c, k);
    }
    if ((st = add_vertex(c, p, id)) != SVAM_OK)
        return st;
    /* the table may not have grown since hash_find (add_vertex does not touch it) */
    c->hk1[slot] = k1;
    c->hk2[slot] = k2;
    c->hv[slot] = *id;
    c->hlen++;
    return SVAM_OK;
}

static svam_status emit_polygon(cx *c, const uint32_t *vid, size_t n, int32_t lin, int32_t lout)
{
    size_t i, m = 0;
    svam_status st;
    if (n < 3)
        return SVAM_OK;
    for (i = 1; i < n; i++)
        if (vid[i] < vid[m])
            m = i;
    for (i = 1; i + 1 < n; i++) {
        uint32_t t[3];
        int32_t l[2];
        t[0] = vid[m];
        t[1] = vid[(m + i) % n];
        t[2] = vid[(m + i + 1) % n];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2])
            continue;
        l[0] = lin;
        l[1] = lout;
        if ((st = svam__vec_push(c->ctx, &c->T, t, 1)) != SVAM_OK ||
            (st = svam__vec_push(c->ctx, &c->L, l, 1)) != SVAM_OK)
            return st;
    }
    return SVAM_OK;
}

/* Parity of the permutation (i, j, p, q) of (0, 1, 2, 3). */
static int perm_even(int i, int j, int p, int q)
{
    int a[4], inv = 0, x, y;
    a[0] = i; a[1] = j; a[2] = p; a[3] = q;
    for (x = 0; x < 4; x++)
        for (y = x + 1; y < 4; y++)
            inv += a[x] > a[y];
    return inv % 2 == 0;
}

/* Classes of the tets around edge (s, t), in the order that makes the dual facet
 * counter-clockwise seen from t (outward for the cell of s); consecutive repeats
 * (co-spherical tets) collapsed. Result in c->ring (uint32). */
static svam_status edge_ring(cx *c, uint32_t t0, uint32_t s, uint32_t t)
{
    const uint32_t *T = c->d->T;
    const int32_t *N = c->d->N;
    uint32_t cur = t0;
    svam_status st;
    size_t guard = 0;
    c->ring.len = 0;
    do {
        const uint32_t *v = T + 4 * (size_t)cur;
        int i = -1, j = -1, p = -1, q = -1, k;
        uint32_t cl = c->cls[cur];
        for (k = 0; k < 4; k++) {
            if (v[k] == s) i = k;
            else if (v[k] == t) j = k;
            else if (p < 0) p = k;
            else q = k;
        }
        if (!perm_even(i, j, p, q)) {
            int x = p;
            p = q;
            q = x;
        }
        /* (s, t, v[p], v[q]) is positive: rotating about s->t goes from v[p] to v[q] */
        if (c->ring.len == 0 || SVAM__VEC_AT(&c->ring, uint32_t, c->ring.len - 1) != cl)
            if ((st = svam__vec_push(c->ctx, &c->ring, &cl, 1)) != SVAM_OK)
                return st;
        if (N[4 * (size_t)cur + (size_t)p] < 0)
            return svam__fail(c->ctx, SVAM_E_INTERNAL, "cells: site %u is on the hull", s);
        cur = (uint32_t)N[4 * (size_t)cur + (size_t)p];
        if (++guard > c->d->nt)
            return svam__fail(c->ctx, SVAM_E_INTERNAL, "cells: broken edge ring");
    } while (cur != t0);
    while (c->ring.len > 1 && SVAM__VEC_AT(&c->ring, uint32_t, c->ring.len - 1) ==
                                  SVAM__VEC_AT(&c->ring, uint32_t, 0))
        c->ring.len--;
    return SVAM_OK;
}

/* Clip the faces in fa (vertices in pa) by plane k into fb/pb, adding the cap. */
static svam_status clip_plane(cx *c, uint32_t s, int k)
{
    size_t f, i;
    svam_status st;
    unsigned char bit = (unsigned char)(1u << k);
    const unsigned char *oc;
    c->fb.len = 0;
    c->pb.len = 0;
    c->segs.len = 0;
    for (f = 0; f < c->fa.len; f++) {
        face F = SVAM__VEC_AT(&c->fa, face, f), G;
        const pv *P = &SVAM__VEC_AT(&c->pa, pv, F.first);
        size_t nin = 0, n = F.len;
        pv cut;
        uint32_t firstx = NONE, lastexit = NONE;
        oc = (const unsigned char *)c->voc.data;
        for (i = 0; i < n; i++)
            nin += !(oc[P[i].v] & bit);
        if (nin == 0)
            continue;
        G.first = (uint32_t)c->pb.len;
        G.other = F.other;
        if (nin == n) {
            if ((st = svam__vec_push(c->ctx, &c->pb, P, n)) != SVAM_OK)
                return st;
            G.len = (uint32_t)n;
            if ((st = svam__vec_push(c->ctx, &c->fb, &G, 1)) != SVAM_OK)
                return st;
            continue;
        }
        memset(&cut, 0, sizeof cut);
        if (F.other >= 0) {
            uint32_t o = (uint32_t)F.other;
            cut.kind = EK_FP;
            cut.a = s < o ? s : o;
            cut.b = s < o ? o : s;
            cut.code = (uint8_t)k;
        } else {
            int j = -1 - F.other;
            cut.kind = EK_BE;
            cut.code = (uint8_t)(j < k ? j * 6 + k : k * 6 + j);
        }
        for (i = 0; i < n; i++) {
            pv cur = P[i];
            uint32_t nxt = P[(i + 1) % n].v;
            int in0, in1;
            P = &SVAM__VEC_AT(&c->pa, pv, F.first);
            cur = P[i];
            oc = (const unsigned char *)c->voc.data;
            in0 = !(oc[cur.v] & bit);
            in1 = !(oc[nxt] & bit);
            if (in0 && (st = svam__vec_push(c->ctx, &c->pb, &cur, 1)) != SVAM_OK)
                return st;
            if (in0 != in1) {
                uint32_t x;
                pv e;
                if ((st = crossing(c, &cur, cur.v, nxt, k, &x)) != SVAM_OK)
                    return st;
                if (in0) {
                    e = cut;
                    e.v = x;
                    lastexit = x;
                } else {
                    e = cur;
                    e.v = x;
                    if (lastexit != NONE) {
                        seg sg;
                        sg.from = x;
                        sg.to = lastexit;
                        sg.id = cut;
                        if ((st = svam__vec_push(c->ctx, &c->segs, &sg, 1)) != SVAM_OK)
                            return st;
                        lastexit = NONE;
                    } else {
                        firstx = x;
                    }
                }
                if ((st = svam__vec_push(c->ctx, &c->pb, &e, 1)) != SVAM_OK)
                    return st;
            }
        }
        if (lastexit != NONE && firstx != NONE) {
            seg sg;
            sg.from = firstx;
            sg.to = lastexit;
            sg.id = cut;
            if ((st = svam__vec_push(c->ctx, &c->segs, &sg, 1)) != SVAM_OK)
                return st;
        }
        G.len = (uint32_t)(c->pb.len - G.first);
        if (G.len >= 3 && (st = svam__vec_push(c->ctx, &c->fb, &G, 1)) != SVAM_OK)
            return st;
        if (G.len < 3)
            c->pb.len = G.first;
    }
    /* chain the cut segments into cap loops */
    {
        seg *S = (seg *)c->segs.data;
        size_t ns = c->segs.len, used = 0;
        while (used < ns) {
            size_t start = used, cur;
            face G;
            G.first = (uint32_t)c->pb.len;
            G.other = -1 - k;
            cur = start;
            for (;;) {
                pv e = S[cur].id;
                size_t m;
                e.v = S[cur].from;
                if ((st = svam__vec_push(c->ctx, &c->pb, &e, 1)) != SVAM_OK)
                    return st;
                /* move the used segment to the front part */
                if (cur != used) {
                    seg tmp = S[cur];
                    S[cur] = S[used];
                    S[used] = tmp;
                }
                cur = used++;
                for (m = used; m < ns; m++)
                    if (S[m].from == S[cur].to)
                        break;
                if (m == ns)
                    break;
                cur = m;
            }
            if (S[cur].to != S[start].from)
                return svam__fail(c->ctx, SVAM_E_INTERNAL,
                                  "cells: open cap on box plane %d (site %u)", k, s);
            G.len = (uint32_t)(c->pb.len - G.first);
            if (G.len >= 3) {
                if ((st = svam__vec_push(c->ctx, &c->fb, &G, 1)) != SVAM_OK)
                    return st;
            } else {
                c->pb.len = G.first;
            }
        }
    }
    {
        svam__vec t = c->fa;
        c->fa = c->fb;
        c->fb = t;
        t = c->pa;
        c->pa = c->pb;
        c->pb = t;
    }
    return SVAM_OK;
}

static svam_status emit_faces(cx *c, uint32_t s)
{
    size_t f, i;
    svam_status st;
    int32_t ls = c->vlab[s];
    for (f = 0; f < c->fa.len; f++) {
        face F = SVAM__VEC_AT(&c->fa, face, f);
        int32_t lo;
        if (F.other >= 0) {
            lo = c->vlab[F.other];
            if (lo == ls || lo < ls)
                continue;
        } else {
            lo = -1;
        }
        c->poly.len = 0;
        for (i = 0; i < F.len; i++) {
            uint32_t v = SVAM__VEC_AT(&c->pa, pv, F.first + i).v;
            if ((st = svam__vec_push(c->ctx, &c->poly, &v, 1)) != SVAM_OK)
                return st;
        }
        if ((st = emit_polygon(c, (uint32_t *)c->poly.data, c->poly.len, ls, lo)) != SVAM_OK)
            return st;
    }
    return SVAM_OK;
}

/* The cell of site s: facets to sites of other labels, and box caps. */
static svam_status do_site(cx *c, uint32_t s)
{
    const uint32_t *T = c->d->T;
    const int32_t *N = c->d->N;
    svam_status st;
    size_t i;
    int32_t ls = c->vlab[s];
    int mixed = 0, crosses = 0;
    uint32_t stamp = s + 1;
    /* star of s */
    c->star.len = 0;
    c->nbr.len = 0;
    if ((st = svam__vec_push(c->ctx, &c->star, &c->inc[s], 1)) != SVAM_OK)
        return st;
    c->tstamp[c->inc[s]] = stamp;
    for (i = 0; i < c->star.len; i++) {
        uint32_t t = SVAM__VEC_AT(&c->star, uint32_t, i);
        int k;
        if (c->oc[c->cls[t]])
            crosses = 1;
        for (k = 0; k < 4; k++) {
            uint32_t w = T[4 * (size_t)t + (size_t)k];
            int32_t u;
            if (w == s)
                continue;
            if (c->vstamp[w] != stamp) {
                uint32_t pair[2];
                c->vstamp[w] = stamp;
                pair[0] = w;
                pair[1] = t;
                if (c->vlab[w] != ls)
                    mixed = 1;
                if ((st = svam__vec_push(c->ctx, &c->nbr, pair, 1)) != SVAM_OK)
                    return st;
            }
            u = N[4 * (size_t)t + (size_t)k];
            if (u < 0)
                return svam__fail(c->ctx, SVAM_E_INTERNAL, "cells: site %u on the hull", s);
            if (c->tstamp[u] != stamp) {
                c->tstamp[u] = stamp;
                if ((st = svam__vec_push(c->ctx, &c->star, &u, 1)) != SVAM_OK)
                    return st;
            }
        }
    }
    if (!mixed && !crosses)
        return SVAM_OK;
    c->fa.len = 0;
    c->pa.len = 0;
    for (i = 0; i < c->nbr.len; i++) {
        const uint32_t *pair = &SVAM__VEC_AT(&c->nbr, uint32_t, 2 * i);
        uint32_t t = pair[0];
        size_t j, n;
        face F;
        if (!crosses && c->vlab[t] == ls)
            continue;
        if (c->pairmin && c->vlab[t] >= 0 && c->vlab[t] != ls) {
            const double *p = site(c, s), *q = site(c, t);
            double dd = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                             (p[2] - q[2]) * (p[2] - q[2]));
            double *pm = &c->pairmin[(size_t)ls * c->ncomp + (size_t)c->vlab[t]];
            if (dd < *pm)
                *pm = dd;
        }
        if ((st = edge_ring(c, pair[1], s, t)) != SVAM_OK)
            return st;
        n = c->ring.len;
        if (n < 3)
            continue; /* a degenerate (zero-area) facet */
        F.first = (uint32_t)c->pa.len;
        F.len = (uint32_t)n;
        F.other = (int32_t)t;
        for (j = 0; j < n; j++) {
            uint32_t a = SVAM__VEC_AT(&c->ring, uint32_t, j);
            uint32_t b = SVAM__VEC_AT(&c->ring, uint32_t, (j + 1) % n);
            pv e;
            if ((st = class_vertex(c, a, &e.v)) != SVAM_OK)
                return st;
            e.kind = EK_VE;
            e.a = a < b ? a : b;
            e.b = a < b ? b : a;
            e.code = 0;
            if ((st = svam__vec_push(c->ctx, &c->pa, &e, 1)) != SVAM_OK)
                return st;
        }
        if ((st = svam__vec_push(c->ctx, &c->fa, &F, 1)) != SVAM_OK)
            return st;
    }
    if (crosses) {
        int k;
        for (k = 0; k < 6; k++)
            if ((st = clip_plane(c, s, k)) != SVAM_OK)
                return st;
    }
    return emit_faces(c, s);
}

static void circumcentre(const double *a, const double *b, const double *c, const double *d,
                         double *out)
{
    double u[3], v[3], w[3], uv[3], vw[3], wu[3], lu, lv, lw, det;
    int k;
    for (k = 0; k < 3; k++) {
        u[k] = b[k] - a[k];
        v[k] = c[k] - a[k];
        w[k] = d[k] - a[k];
    }
    uv[0] = u[1] * v[2] - u[2] * v[1];
    uv[1] = u[2] * v[0] - u[0] * v[2];
    uv[2] = u[0] * v[1] - u[1] * v[0];
    vw[0] = v[1] * w[2] - v[2] * w[1];
    vw[1] = v[2] * w[0] - v[0] * w[2];
    vw[2] = v[0] * w[1] - v[1] * w[0];
    wu[0] = w[1] * u[2] - w[2] * u[1];
    wu[1] = w[2] * u[0] - w[0] * u[2];
    wu[2] = w[0] * u[1] - w[1] * u[0];
    lu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    lv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    lw = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    det = 2.0 * (u[0] * vw[0] + u[1] * vw[1] + u[2] * vw[2]);
    /* a real (exactly positive) tet whose rounded determinant cancelled: take the
     * adaptive one, whose sign is exact (only far-away Voronoi vertices get here) */
    if (!(det > 0))
        det = 2.0 * svam_orient3d(a, b, c, d);
    for (k = 0; k < 3; k++) {
        out[k] = a[k] + (lu * vw[k] + lv * wu[k] + lw * uv[k]) / det;
        if (!isfinite(out[k]))
            out[k] = (lu * vw[k] + lv * wu[k] + lw * uv[k]) >= 0 ? 1e300 : -1e300;
    }
}

/* Voronoi vertex classes: tets whose circumspheres coincide exactly (the fifth point of
 * a neighbour lies on the sphere) are one Voronoi vertex. */
static svam_status classes(cx *c)
{
    const svam_delaunay *d = c->d;
    svam__uf uf;
    size_t t;
    svam_status st = svam__uf_init(c->ctx, &uf, d->nt);
    if (st)
        return st;
    for (t = 0; t < d->nt; t++) {
        const uint32_t *v = d->T + 4 * t;
        int k;
        for (k = 0; k < 4; k++) {
            int32_t u = d->N[4 * t + (size_t)k];
            const uint32_t *w;
            uint32_t opp = 0;
            int j, m;
            if (u < 0 || (size_t)u < t)
                continue;
            w = d->T + 4 * (size_t)u;
            for (j = 0; j < 4; j++) {
                int shared = 0;
                for (m = 0; m < 4; m++)
                    shared |= w[j] == v[m];
                if (!shared)
                    opp = w[j];
            }
            if (svam_insphere_sign(site(c, v[0]), site(c, v[1]), site(c, v[2]), site(c, v[3]),
                                   site(c, opp)) == 0)
                svam__uf_union(&uf, (uint32_t)t, (uint32_t)u);
        }
    }
    for (t = 0; t < d->nt; t++) {
        uint32_t r = svam__uf_find(&uf, (uint32_t)t);
        c->cls[t] = r;
        c->cvid[t] = NONE;
        if (r == t) {
            const uint32_t *v = d->T + 4 * t;
            circumcentre(site(c, v[0]), site(c, v[1]), site(c, v[2]), site(c, v[3]),
                         c->cc + 3 * t);
            c->oc[t] = outcode(c, c->cc + 3 * t);
        }
    }
    for (t = 0; t < d->nt; t++) {
        const uint32_t *v = d->T + 4 * t;
        int k;
        for (k = 0; k < 4; k++)
            c->inc[v[k]] = (uint32_t)t;
    }
    svam__uf_free(c->ctx, &uf);
    return SVAM_OK;
}

static void cx_free(cx *c)
{
    svam__free(c->ctx, c->inc);
    svam__free(c->ctx, c->cls);
    svam__free(c->ctx, c->cc);
    svam__free(c->ctx, c->oc);
    svam__free(c->ctx, c->cvid);
    svam__free(c->ctx, c->tstamp);
    svam__free(c->ctx, c->vstamp);
    svam__free(c->ctx, c->hk1);
    svam__free(c->ctx, c->hk2);
    svam__free(c->ctx, c->hv);
    svam__vec_free(c->ctx, &c->V);
    svam__vec_free(c->ctx, &c->voc);
    svam__vec_free(c->ctx, &c->T);
    svam__vec_free(c->ctx, &c->L);
    svam__vec_free(c->ctx, &c->star);
    svam__vec_free(c->ctx, &c->nbr);
    svam__vec_free(c->ctx, &c->ring);
    svam__vec_free(c->ctx, &c->fa);
    svam__vec_free(c->ctx, &c->fb);
    svam__vec_free(c->ctx, &c->pa);
    svam__vec_free(c->ctx, &c->pb);
    svam__vec_free(c->ctx, &c->segs);
    svam__vec_free(c->ctx, &c->poly);
}

/* Build the interface complex of the labelled Delaunay d into c (V, T, L). */
static svam_status build_cells(cx *c)
{
    const svam_delaunay *d = c->d;
    size_t nt = d->nt ? d->nt : 1, nv = d->nv ? d->nv : 1, s;
    svam_status st;
    c->inc = svam__malloc_array(c->ctx, nv, sizeof *c->inc);
    c->cls = svam__malloc_array(c->ctx, nt, sizeof *c->cls);
    c->cc = svam__malloc_array(c->ctx, nt, 3 * sizeof *c->cc);
    c->oc = svam__calloc(c->ctx, nt, 1);
    c->cvid = svam__malloc_array(c->ctx, nt, sizeof *c->cvid);
    c->tstamp = svam__calloc(c->ctx, nt, sizeof *c->tstamp);
    c->vstamp = svam__calloc(c->ctx, nv, sizeof *c->vstamp);
    if (!c->inc || !c->cls || !c->cc || !c->oc || !c->cvid || !c->tstamp || !c->vstamp)
        return svam__nomem(c->ctx, "cells");
    if ((st = classes(c)) != SVAM_OK)
        return st;
    for (s = 0; s < d->nv; s++) {
        if (c->vlab[s] < 0)
            continue;
        if ((s & 0x3FFF) == 0x3FFF &&
            (st = svam__progress(c->ctx, "cells", (double)s / (double)d->nv)) != SVAM_OK)
            return st;
        if ((st = do_site(c, (uint32_t)s)) != SVAM_OK)
            return st;
    }
    return SVAM_OK;
}

/* Exact weld of the output vertices (coincident constructions), drop triangles that
 * became degenerate, then per-cell triangle lists. */
static svam_status finish_cells(svam_ctx *ctx, cx *c, size_t ncomp, svam_cells *out)
{
    uint32_t *vid = NULL, *rep = NULL;
    size_t nu = 0, i, nt = 0;
    uint32_t *T = (uint32_t *)c->T.data;
    int32_t *L = (int32_t *)c->L.data;
    svam_status st;
    if (c->V.len == 0 || c->T.len == 0)
        return svam__fail(ctx, SVAM_E_INTERNAL, "cells: no facets were produced");
    if ((st = svam__weld_exact(ctx, (const double *)c->V.data, c->V.len, &vid, &rep, &nu)))
        return st;
    for (i = 0; i < c->T.len; i++) {
        uint32_t a = vid[T[3 * i]], b = vid[T[3 * i + 1]], e = vid[T[3 * i + 2]];
        if (a == b || b == e || a == e)
            continue;
        T[3 * nt] = a;
        T[3 * nt + 1] = b;
        T[3 * nt + 2] = e;
        L[2 * nt] = L[2 * i];
        L[2 * nt + 1] = L[2 * i + 1];
        nt++;
    }
    out->V = svam__malloc_array(ctx, nu, 3 * sizeof *out->V);
    out->cell_first = svam__calloc(ctx, ncomp + 1, sizeof *out->cell_first);
    if (!out->V || !out->cell_first) {
        svam__free(ctx, vid);
        svam__free(ctx, rep);
        return svam__nomem(ctx, "cells output");
    }
    for (i = 0; i < nu; i++)
        memcpy(out->V + 3 * i, (const double *)c->V.data + 3 * (size_t)rep[i], 3 * sizeof(double));
    svam__free(ctx, vid);
    svam__free(ctx, rep);
    out->nv = nu;
    out->nt = nt;
    c->T.len = nt;
    c->L.len = nt;
    out->T = svam__vec_release(&c->T);
    out->label = svam__vec_release(&c->L);
    for (i = 0; i < nt; i++) {
        out->cell_first[out->label[2 * i] + 1]++;
        if (out->label[2 * i + 1] >= 0)
            out->cell_first[out->label[2 * i + 1] + 1]++;
    }
    for (i = 0; i < ncomp; i++)
        out->cell_first[i + 1] += out->cell_first[i];
    out->cell_tris = svam__malloc_array(ctx, out->cell_first[ncomp] + 1, sizeof *out->cell_tris);
    out->cell_flip = svam__malloc(ctx, out->cell_first[ncomp] + 1);
    out->cell_volume = svam__calloc(ctx, ncomp, sizeof *out->cell_volume);
    if (!out->cell_tris || !out->cell_flip || !out->cell_volume)
        return svam__nomem(ctx, "cells output");
    {
        uint32_t *pos = svam__malloc_array(ctx, ncomp + 1, sizeof *pos);
        if (!pos)
            return svam__nomem(ctx, "cells output");
        memcpy(pos, out->cell_first, (ncomp + 1) * sizeof *pos);
        for (i = 0; i < nt; i++) {
            int32_t a = out->label[2 * i], b = out->label[2 * i + 1];
            out->cell_tris[pos[a]] = (uint32_t)i;
            out->cell_flip[pos[a]++] = 0;
            if (b >= 0) {
                out->cell_tris[pos[b]] = (uint32_t)i;
                out->cell_flip[pos[b]++] = 1;
            }
        }
        svam__free(ctx, pos);
    }
    return SVAM_OK;
}

/* Each cell closed and consistently oriented (every edge used once in each direction),
 * volumes summing to the box. */
static svam_status verify_cells(svam_ctx *ctx, svam_cells *out)
{
    size_t c, i;
    double ctr[3], boxv = 1, sum = 0;
    int a;
    svam_status st = SVAM_OK;
    uint64_t *key = NULL;
    uint32_t *val = NULL;
    size_t maxn = 0;
    for (a = 0; a < 3; a++) {
        ctr[a] = 0.5 * (out->box[a] + out->box[a + 3]);
        boxv *= out->box[a + 3] - out->box[a];
    }
    for (c = 0; c < out->ncomp; c++)
        if (out->cell_first[c + 1] - out->cell_first[c] > maxn)
            maxn = out->cell_first[c + 1] - out->cell_first[c];
    key = svam__malloc_array(ctx, 3 * maxn + 1, sizeof *key);
    val = svam__malloc_array(ctx, 3 * maxn + 1, sizeof *val);
    if (!key || !val) {
        st = svam__nomem(ctx, "cell check");
        goto done;
    }
    for (c = 0; c < out->ncomp; c++) {
        size_t n = 0, lo = out->cell_first[c], hi = out->cell_first[c + 1];
        double vol = 0;
        for (i = lo; i < hi; i++) {
            const uint32_t *t = out->T + 3 * (size_t)out->cell_tris[i];
            uint32_t v[3];
            double p[3][3];
            int k;
            v[0] = t[0];
            v[1] = out->cell_flip[i] ? t[2] : t[1];
            v[2] = out->cell_flip[i] ? t[1] : t[2];
            for (k = 0; k < 3; k++) {
                uint64_t x = v[k], y = v[(k + 1) % 3];
                int b;
                key[n] = x < y ? (x << 32 | y) : (y << 32 | x);
                val[n++] = x < y;
                for (b = 0; b < 3; b++)
                    p[k][b] = out->V[3 * (size_t)v[k] + (size_t)b] - ctr[b];
            }
            vol += (p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) -
                    p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0]) +
                    p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0])) / 6.0;
        }
        if ((st = svam__radix_sort_u64(ctx, key, val, n)) != SVAM_OK)
            goto done;
        for (i = 0; i < n; i += 2) {
            if (i + 1 >= n || key[i + 1] != key[i] || val[i] == val[i + 1] ||
                (i + 2 < n && key[i + 2] == key[i])) {
                st = svam__fail(ctx, SVAM_E_INTERNAL,
                                "cells: cell %zu is not a closed oriented manifold (edge %u-%u)",
                                c, (unsigned)(key[i] >> 32), (unsigned)(key[i] & 0xFFFFFFFFu));
                goto done;
            }
        }
        out->cell_volume[c] = vol;
        if (!(vol > 0)) {
            st = svam__fail(ctx, SVAM_E_INTERNAL, "cells: cell %zu has volume %g", c, vol);
            goto done;
        }
        sum += vol;
    }
    if (!(fabs(sum - boxv) <= 1e-9 * boxv))
        st = svam__fail(ctx, SVAM_E_INTERNAL,
                        "cells: the cells' volumes sum to %.17g, the box's is %.17g", sum, boxv);
done:
    svam__free(ctx, key);
    svam__free(ctx, val);
    return st;
}

/* ---- entry ------------------------------------------------------------------------- */

svam_status svam__cells_from_delaunay(svam_ctx *ctx, const svam_delaunay *d,
                                      const int32_t *vlab, size_t ncomp, double *pairmin,
                                      svam_cells *out)
{
    cx c;
    svam_status st;
    size_t i;
    memset(&c, 0, sizeof c);
    c.ctx = ctx;
    c.d = d;
    c.vlab = vlab;
    c.ncomp = ncomp;
    for (i = 0; i < 3; i++) {
        c.lo[i] = out->box[i];
        c.hi[i] = out->box[i + 3];
    }
    svam__vec_init(&c.V, 3 * sizeof(double));
    svam__vec_init(&c.voc, 1);
    svam__vec_init(&c.T, 3 * sizeof(uint32_t));
    svam__vec_init(&c.L, 2 * sizeof(int32_t));
    svam__vec_init(&c.star, sizeof(uint32_t));
    svam__vec_init(&c.nbr, 2 * sizeof(uint32_t));
    svam__vec_init(&c.ring, sizeof(uint32_t));
    svam__vec_init(&c.fa, sizeof(face));
    svam__vec_init(&c.fb, sizeof(face));
    svam__vec_init(&c.pa, sizeof(pv));
    svam__vec_init(&c.pb, sizeof(pv));
    svam__vec_init(&c.segs, sizeof(seg));
    svam__vec_init(&c.poly, sizeof(uint32_t));
    c.pairmin = pairmin;
    for (i = 0; pairmin && i < ncomp * ncomp; i++)
        pairmin[i] = HUGE_VAL;
    st = build_cells(&c);
    if (!st)
        st = finish_cells(ctx, &c, ncomp, out);
    if (!st)
        st = verify_cells(ctx, out);
    cx_free(&c);
    return st;
}
