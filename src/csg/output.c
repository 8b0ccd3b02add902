/* csg/output.c — from kept fragments to a triangle mesh: exact vertex welding, exact
 * T-junction resolution, triangulation of convex polygons, vertex copies where the
 * result touches itself, final rounding (the check that follows is in check.c).
 * Based on: plane-based vertex identity (Campen & Kobbelt 2010; Nehring-Wirxel,
 * Trettner & Kobbelt 2021: T-junctions resolved by exact point-on-edge tests). */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include "svam/mesh.h"
#include "svam/predicates.h"
#include <math.h>
#include <stdlib.h>

#define WELD_CELL 0.125 /* grid units; approximations err by < 1e-7 */

typedef struct outb {
    csg_state *S;
    uint32_t *canon;   /* #verts: representative vertex id (UINT32_MAX unused) */
    double *pt;        /* #verts×3 approximate points of used vertices */
    svam__vec poly;    /* uint32 canonical ids of every kept fragment, output order */
    svam__vec flat;    /* uint8 per poly entry: inserted on an edge (collinear) */
    svam__vec poff;    /* uint32 offsets per kept polygon (+1) */
    svam__vec pfrag;   /* uint32 fragment index per kept polygon */
} outb;

static uint64_t cell_key(const double *p, double cell)
{
    uint64_t k = 0;
    int i;
    for (i = 0; i < 3; i++) {
        int64_t c = (int64_t)floor(p[i] / cell) + ((int64_t)1 << 19);
        if (c < 0)
            c = 0;
        if (c > ((int64_t)1 << 20) - 1)
            c = ((int64_t)1 << 20) - 1;
        k = (k << 20) | (uint64_t)c;
    }
    return k;
}

static int vtx_equal(const csg_state *S, uint32_t i, uint32_t j)
{
    const svam__vtx *a = &SVAM__VEC_AT(&S->verts, svam__vtx, i);
    const svam__vtx *b = &SVAM__VEC_AT(&S->verts, svam__vtx, j);
    const svam__hom *ha, *hb;
    int eq;
    if (a->p[0] < 0 && b->p[0] < 0)
        return 0; /* distinct snapped input positions (merged up front) */
    eq = svam__vtx_equal_planes(a, b, (const svam__plane *)S->planes.data);
    if (eq >= 0)
        return eq;
    ha = svam__csg_hom((csg_state *)S, i);
    if (!ha)
        return -1;
    {
        svam__hom copy = *ha;
        hb = svam__csg_hom((csg_state *)S, j);
        if (!hb)
            return -1;
        return svam__hom_equal(&copy, hb);
    }
}

/* Sorted (key, id) index of a point set for neighbourhood probes, with an open-addressing
 * table from a cell key to its run in the sorted arrays. */
typedef struct pindex {
    uint64_t *key;
    uint32_t *id;
    size_t n;
    double cell;
    uint64_t *hkey;   /* #hsize cell keys (UINT64_MAX = empty) */
    uint32_t *hstart; /* #hsize run start */
    size_t hsize;
} pindex;

static uint64_t hmix(uint64_t x)
{
    x ^= x >> 31;
    x *= 0x9e3779b97f4a7c15ULL;
    x ^= x >> 29;
    return x;
}

static svam_status pindex_build(svam_ctx *ctx, pindex *ix, const double *pt, const uint32_t *ids,
                                size_t n, double cell)
{
    size_t i;
    svam_status st;
    ix->n = n;
    ix->cell = cell;
    ix->hsize = 16;
    while (ix->hsize < 2 * n)
        ix->hsize *= 2;
    ix->key = (uint64_t *)svam__malloc_array(ctx, n ? n : 1, sizeof(uint64_t));
    ix->id = (uint32_t *)svam__malloc_array(ctx, n ? n : 1, sizeof(uint32_t));
    ix->hkey = (uint64_t *)svam__malloc_array(ctx, ix->hsize, sizeof(uint64_t));
    ix->hstart = (uint32_t *)svam__malloc_array(ctx, ix->hsize, sizeof(uint32_t));
    if (!ix->key || !ix->id || !ix->hkey || !ix->hstart)
        return svam__nomem(ctx, "csg point index");
    for (i = 0; i < n; i++) {
        ix->key[i] = cell_key(pt + 3 * (size_t)ids[i], cell);
        ix->id[i] = ids[i];
    }
    st = svam__radix_sort_u64(ctx, ix->key, ix->id, n);
    if (st)
        return st;
    for (i = 0; i < ix->hsize; i++)
        ix->hkey[i] = UINT64_MAX;
    for (i = 0; i < n; i++) {
        size_t h;
        if (i > 0 && ix->key[i] == ix->key[i - 1])
            continue;
        h = hmix(ix->key[i]) & (ix->hsize - 1);
        while (ix->hkey[h] != UINT64_MAX)
            h = (h + 1) & (ix->hsize - 1);
        ix->hkey[h] = ix->key[i];
        ix->hstart[h] = (uint32_t)i;
    }
    return SVAM_OK;
}

/* First index of cell k in the sorted arrays, or n. */
static size_t pindex_find(const pindex *ix, uint64_t k)
{
    size_t h = hmix(k) & (ix->hsize - 1);
    while (ix->hkey[h] != UINT64_MAX) {
        if (ix->hkey[h] == k)
            return ix->hstart[h];
        h = (h + 1) & (ix->hsize - 1);
    }
    return ix->n;
}

static void pindex_free(svam_ctx *ctx, pindex *ix)
{
    svam__free(ctx, ix->key);
    svam__free(ctx, ix->id);
    svam__free(ctx, ix->hkey);
    svam__free(ctx, ix->hstart);
    ix->key = NULL;
    ix->id = NULL;
    ix->hkey = NULL;
    ix->hstart = NULL;
}

static svam_status weld(outb *O, const uint32_t *used, size_t nused)
{
    csg_state *S = O->S;
    pindex ix;
    size_t u;
    svam_status st = pindex_build(S->ctx, &ix, O->pt, used, nused, WELD_CELL);
    if (st) {
        pindex_free(S->ctx, &ix);
        return st;
    }
    for (u = 0; u < nused; u++) {
        uint32_t i = used[u];
        const double *p = O->pt + 3 * (size_t)i;
        int dx, dy, dz, found = 0;
        double q[3];
        if (i < S->norig)
            continue; /* input grid points are distinct already; new ones look for them */
        for (dx = -1; dx <= 1 && !found; dx += 2)
            for (dy = -1; dy <= 1 && !found; dy += 2)
                for (dz = -1; dz <= 1 && !found; dz += 2) {
                    uint64_t k;
                    size_t r;
                    q[0] = p[0] + dx * 0.25 * WELD_CELL;
                    q[1] = p[1] + dy * 0.25 * WELD_CELL;
                    q[2] = p[2] + dz * 0.25 * WELD_CELL;
                    k = cell_key(q, WELD_CELL);
                    for (r = pindex_find(&ix, k); r < ix.n && ix.key[r] == k && !found; r++) {
                        uint32_t j = ix.id[r];
                        const double *pj = O->pt + 3 * (size_t)j;
                        if (j >= i || O->canon[j] != j)
                            continue;
                        if (fabs(pj[0] - p[0]) > 1e-6 || fabs(pj[1] - p[1]) > 1e-6 ||
                            fabs(pj[2] - p[2]) > 1e-6)
                            continue;
                        {
                            int eq = vtx_equal(S, i, j);
                            if (eq < 0) {
                                pindex_free(S->ctx, &ix);
                                return SVAM_E_NOMEM;
                            }
                            if (eq) {
                                O->canon[i] = j;
                                found = 1;
                            }
                        }
                    }
                }
    }
    pindex_free(S->ctx, &ix);
    return SVAM_OK;
}

/* ---- T-junctions -------------------------------------------------------------------- */

typedef struct hedge {
    uint64_t key;           /* min<<32 | max */
    uint32_t poly;          /* kept polygon */
    unsigned edge : 30;     /* edge index i in the fragment's own order */
    unsigned fwd : 1;       /* runs from min to max */
    unsigned unmatched : 1; /* in a group whose directions do not cancel */
} hedge;

/* Sign of the oriented plane of edge i of fragment f at vertex vid (-2: out of memory). */
static int side_fe(const csg_state *S, const csg_frag *f, uint32_t i, uint32_t vid)
{
    svam__plane q;
    svam__csg_fe_plane(S, f, i, &q);
    return svam__csg_side((csg_state *)S, vid, &q);
}

/* Is w strictly inside edge i of fragment f (exactly)? 1 yes, 0 no, -1 out of memory. */
static int on_open_edge(const csg_state *S, const csg_frag *f, uint32_t i, uint32_t w)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    uint32_t n = f->n;
    int s = side_fe(S, f, (i + n - 1) % n, w);
    if (s != -1)
        return s == -2 ? -1 : 0;
    s = side_fe(S, f, (i + 1) % n, w);
    if (s != -1)
        return s == -2 ? -1 : 0;
    s = side_fe(S, f, i, w);
    if (s != 0)
        return s == -2 ? -1 : 0;
    s = svam__csg_side((csg_state *)S, w, &pl[S->m[f->mesh].sup[f->tri]]);
    return s == -2 ? -1 : s == 0;
}

typedef struct ins {
    uint32_t poly, edge; /* inserted into edge `edge` (fragment order) of kept polygon */
    double t;            /* approximate parameter along the edge */
    uint32_t v;
} ins;

static int cmp_ins(const void *a, const void *b)
{
    const ins *x = (const ins *)a, *y = (const ins *)b;
    if (x->poly != y->poly)
        return x->poly < y->poly ? -1 : 1;
    if (x->edge != y->edge)
        return x->edge < y->edge ? -1 : 1;
    if (x->t != y->t)
        return x->t < y->t ? -1 : 1;
    return x->v < y->v ? -1 : x->v > y->v;
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* Canonical endpoints (fragment order) of edge i of kept polygon k. */
static void edge_ends(const outb *O, const csg_frag *f, uint32_t i, uint32_t *u, uint32_t *v)
{
    *u = O->canon[svam__csg_fe(O->S, f, (i + f->n - 1) % f->n).vid];
    *v = O->canon[svam__csg_fe(O->S, f, i).vid];
}

static svam_status find_tjunctions(outb *O, const uint32_t *kept, size_t nk, svam__vec *insv)
{
    csg_state *S = O->S;
    svam__vec cv, cands;
    size_t k, i, j, nh;
    hedge *H = NULL;
    uint64_t *kk = NULL;
    uint32_t *vv = NULL;
    pindex ix;
    double cell = 0.0;
    svam_status st = SVAM_OK;
    memset(&ix, 0, sizeof ix);
    svam__vec_init(&cv, sizeof(uint32_t));
    svam__vec_init(&cands, sizeof(uint32_t));
    for (k = 0, nh = 0; k < nk; k++)
        nh += SVAM__VEC_AT(&S->frags, csg_frag, kept[k]).n;
    /* the half-edges, and their keys sorted (stably: (poly, edge) order within a key)
       with their indices */
    H = (hedge *)svam__malloc_array(S->ctx, nh ? nh : 1, sizeof(hedge));
    kk = (uint64_t *)svam__malloc_array(S->ctx, nh ? nh : 1, sizeof(uint64_t));
    vv = (uint32_t *)svam__malloc_array(S->ctx, nh ? nh : 1, sizeof(uint32_t));
    if (!H || !kk || !vv) {
        st = svam__nomem(S->ctx, "csg edges");
        goto done;
    }
    for (k = 0, j = 0; k < nk; k++) {
        const csg_frag *f = &SVAM__VEC_AT(&S->frags, csg_frag, kept[k]);
        for (i = 0; i < f->n; i++, j++) {
            uint32_t u, v;
            edge_ends(O, f, (uint32_t)i, &u, &v);
            if (f->keep < 0) {
                uint32_t t = u;
                u = v;
                v = t;
            }
            H[j].key = kk[j] = u < v ? ((uint64_t)u << 32) | v : ((uint64_t)v << 32) | u;
            H[j].fwd = u < v;
            H[j].unmatched = 0;
            H[j].poly = (uint32_t)k;
            H[j].edge = (unsigned)i;
            vv[j] = (uint32_t)j;
        }
    }
    st = svam__radix_sort_u64(S->ctx, kk, vv, nh);
    if (st)
        goto done;
    /* mark unbalanced groups, and those with an edge of a fragment near the other input
       (where the inputs may touch without cutting each other: a vertex of one lies inside
       an edge of the other that is balanced): their half-edges are candidates for
       splitting, their ends candidates for insertion */
    for (i = 0; i < nh; i = j) {
        int bal = 0, near = 0;
        for (j = i; j < nh && kk[j] == kk[i]; j++) {
            bal += H[vv[j]].fwd ? 1 : -1;
            near |= SVAM__VEC_AT(&S->frags, csg_frag, kept[H[vv[j]].poly]).near_other;
        }
        if (bal != 0 || near) {
            for (k = i; k < j; k++) {
                uint32_t e[2];
                e[0] = (uint32_t)(kk[k] >> 32);
                e[1] = (uint32_t)kk[k];
                H[vv[k]].unmatched = 1;
                if (svam__vec_push(S->ctx, &cv, e, 2)) {
                    st = svam__nomem(S->ctx, "csg edges");
                    goto done;
                }
            }
        }
    }
    if (cv.len == 0)
        goto done;
    qsort(cv.data, cv.len, sizeof(uint32_t), cmp_u32);
    for (i = 0, j = 0; i < cv.len; i++)
        if (j == 0 || SVAM__VEC_AT(&cv, uint32_t, i) != SVAM__VEC_AT(&cv, uint32_t, j - 1))
            SVAM__VEC_AT(&cv, uint32_t, j++) = SVAM__VEC_AT(&cv, uint32_t, i);
    cv.len = j;
    /* probe cell: median length of unmatched edges (at least 1/8 unit) */
    {
        double tot = 0.0;
        size_t cnt = 0;
        for (i = 0; i < nh; i++)
            if (H[i].unmatched) {
                const double *a = O->pt + 3 * (H[i].key >> 32), *b = O->pt + 3 * (uint32_t)H[i].key;
                tot += sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                            (a[2] - b[2]) * (a[2] - b[2]));
                cnt++;
            }
        cell = cnt ? 0.5 * tot / cnt : 1.0;
        if (cell < WELD_CELL)
            cell = WELD_CELL;
    }
    st = pindex_build(S->ctx, &ix, O->pt, (const uint32_t *)cv.data, cv.len, cell);
    if (st)
        goto done;
    for (i = 0; i < nh && !st; i++) {
        const csg_frag *f;
        uint32_t u, v, s, nsteps;
        const double *a, *b;
        double d[3], len2;
        if (!H[i].unmatched)
            continue;
        f = &SVAM__VEC_AT(&S->frags, csg_frag, kept[H[i].poly]);
        edge_ends(O, f, H[i].edge, &u, &v);
        a = O->pt + 3 * (size_t)u;
        b = O->pt + 3 * (size_t)v;
        d[0] = b[0] - a[0];
        d[1] = b[1] - a[1];
        d[2] = b[2] - a[2];
        len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        nsteps = (uint32_t)(sqrt(len2) / cell) + 1;
        cands.len = 0;
        for (s = 0; s < nsteps && !st; s++) {
            double q0[3], q1[3];
            int64_t c0[3], c1[3], x, y, z;
            int kk;
            for (kk = 0; kk < 3; kk++) {
                double p0 = a[kk] + d[kk] * s / nsteps, p1 = a[kk] + d[kk] * (s + 1) / nsteps;
                q0[kk] = (p0 < p1 ? p0 : p1) - 1e-6;
                q1[kk] = (p0 < p1 ? p1 : p0) + 1e-6;
                c0[kk] = (int64_t)floor(q0[kk] / cell);
                c1[kk] = (int64_t)floor(q1[kk] / cell);
            }
            for (x = c0[0]; x <= c1[0]; x++)
                for (y = c0[1]; y <= c1[1]; y++)
                    for (z = c0[2]; z <= c1[2]; z++) {
                        uint64_t key;
                        size_t r;
                        double cc[3];
                        cc[0] = ((double)x + 0.5) * cell;
                        cc[1] = ((double)y + 0.5) * cell;
                        cc[2] = ((double)z + 0.5) * cell;
                        key = cell_key(cc, cell);
                        for (r = pindex_find(&ix, key); r < ix.n && ix.key[r] == key; r++) {
                            uint32_t w = ix.id[r];
                            const double *p = O->pt + 3 * (size_t)w;
                            double t, e[3];
                            if (w == u || w == v)
                                continue;
                            t = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / len2;
                            if (t <= -1e-9 || t >= 1 + 1e-9)
                                continue;
                            e[0] = a[0] + t * d[0] - p[0];
                            e[1] = a[1] + t * d[1] - p[1];
                            e[2] = a[2] + t * d[2] - p[2];
                            if (e[0] * e[0] + e[1] * e[1] + e[2] * e[2] > 1e-10)
                                continue;
                            if (svam__vec_push(S->ctx, &cands, &w, 1))
                                st = svam__nomem(S->ctx, "csg edges");
                        }
                    }
        }
        if (st)
            break;
        if (cands.len > 1)
            qsort(cands.data, cands.len, sizeof(uint32_t), cmp_u32);
        for (s = 0; s < cands.len && !st; s++) {
            uint32_t w = SVAM__VEC_AT(&cands, uint32_t, s);
            const double *p = O->pt + 3 * (size_t)w;
            ins in;
            if (s && w == SVAM__VEC_AT(&cands, uint32_t, s - 1))
                continue;
            {
                int on = on_open_edge(S, f, H[i].edge, w);
                if (on < 0) {
                    st = SVAM_E_NOMEM;
                    break;
                }
                if (!on)
                    continue;
            }
            in.poly = H[i].poly;
            in.edge = H[i].edge;
            in.v = w;
            in.t = ((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1] + (p[2] - a[2]) * d[2]) / len2;
            if (svam__vec_push(S->ctx, insv, &in, 1))
                st = svam__nomem(S->ctx, "csg edges");
        }
    }
done:
    pindex_free(S->ctx, &ix);
    svam__free(S->ctx, H);
    svam__free(S->ctx, kk);
    svam__free(S->ctx, vv);
    svam__vec_free(S->ctx, &cv);
    svam__vec_free(S->ctx, &cands);
    return st;
}

/* ---- triangulation ------------------------------------------------------------------ */

/* Triangulate a convex polygon whose vertices flagged flat lie on the segment between
 * their neighbours: always cut off a corner next to a flat vertex (so no triangle is
 * degenerate), and fan once none is left. The fallback of strip_triangulate. */
static svam_status ear_triangulate(svam_ctx *ctx, uint32_t *v, uint8_t *flat, uint32_t n,
                                   svam__vec *tris)
{
    while (n > 3) {
        uint32_t i, c = n;
        for (i = 0; i < n && c == n; i++)
            if (!flat[i] && (flat[(i + 1) % n] || flat[(i + n - 1) % n]))
                c = i;
        if (c == n) {
            for (i = 1; i + 1 < n; i++) {
                uint32_t t[3];
                t[0] = v[0];
                t[1] = v[i];
                t[2] = v[i + 1];
                if (svam__vec_push(ctx, tris, t, 3))
                    return svam__nomem(ctx, "csg triangles");
            }
            return SVAM_OK;
        }
        {
            uint32_t t[3], p = (c + n - 1) % n, q = (c + 1) % n;
            t[0] = v[p];
            t[1] = v[c];
            t[2] = v[q];
            if (svam__vec_push(ctx, tris, t, 3))
                return svam__nomem(ctx, "csg triangles");
            flat[p] = flat[q] = 0;
            memmove(v + c, v + c + 1, (n - c - 1) * sizeof *v);
            memmove(flat + c, flat + c + 1, (n - c - 1) * sizeof *flat);
            n--;
        }
    }
    if (n == 3 && svam__vec_push(ctx, tris, v, 3))
        return svam__nomem(ctx, "csg triangles");
    return SVAM_OK;
}

/* Scratch of strip_triangulate, #n each. */
typedef struct strip_tmp {
    svam__vec side; /* int32: side of the polygon edge i -> i+1 (runs of flat vertices) */
    svam__vec cc;   /* int32: corners (unflagged vertices) among 0..i-1, #n+1 */
    svam__vec w;    /* uint32: the polygon rotated to start at a corner */
} strip_tmp;

/* Is rotated vertex k on side sd? (A corner is on two sides, a flat vertex on one.) */
static int on_side(const int32_t *side, uint32_t n, uint32_t k, int32_t sd)
{
    return side[k] == sd || side[(k + n - 1) % n] == sd;
}

/* Triangulate a convex polygon (vertex ids v, #n; flat as for ear_triangulate) as a strip
 * that zigzags between its two chains, taking the shorter new diagonal (pt: #ids×3
 * approximate points): the triangles of a long fragment stay local, where a fan would
 * make slivers across all of it (which the final check then pairs with everything near).
 * Three vertices of a convex polygon are collinear only on one side (a run of flat
 * vertices between two corners), so a triangle is kept off any single side, and so is
 * the polygon left over. */
static svam_status strip_triangulate(svam_ctx *ctx, uint32_t *v, uint8_t *flat, uint32_t n,
                                     const double *pt, strip_tmp *tmp, svam__vec *tris)
{
    int32_t *side, *cc;
    uint32_t *w, s = 0, i, L, R;
    if (n <= 3)
        return ear_triangulate(ctx, v, flat, n, tris);
    while (s < n && flat[s])
        s++;
    tmp->side.len = tmp->cc.len = tmp->w.len = 0;
    if (s == n || svam__vec_push(ctx, &tmp->side, NULL, n) || svam__vec_push(ctx, &tmp->cc, NULL, n + 1) ||
        svam__vec_push(ctx, &tmp->w, NULL, n))
        return s == n ? ear_triangulate(ctx, v, flat, n, tris) : svam__nomem(ctx, "csg triangles");
    side = (int32_t *)tmp->side.data;
    cc = (int32_t *)tmp->cc.data;
    w = (uint32_t *)tmp->w.data;
    cc[0] = 0;
    for (i = 0; i < n; i++) {
        int corner = !flat[(s + i) % n];
        w[i] = v[(s + i) % n];
        side[i] = i == 0 ? 0 : side[i - 1] + corner;
        cc[i + 1] = cc[i] + corner;
    }
    /* the polygon left is the chain L..R and the edge R -> L */
    L = 0;
    R = n - 1;
    while (R - L >= 2) {
        /* option a: triangle (L, L+1, R); option b: (L, R-1, R) */
        int oka = !on_side(side, n, R, side[L]) && (R - L - 1 < 2 || cc[R] - cc[L + 2] > 0);
        int okb = !on_side(side, n, L, side[R - 1]) && (R - L - 1 < 2 || cc[R - 1] - cc[L + 1] > 0);
        uint32_t t[3];
        if (oka && okb) {
            const double *a1 = pt + 3 * (size_t)w[L + 1], *r0 = pt + 3 * (size_t)w[R];
            const double *l0 = pt + 3 * (size_t)w[L], *b1 = pt + 3 * (size_t)w[R - 1];
            double da = 0.0, db = 0.0;
            int k;
            for (k = 0; k < 3; k++) {
                da += (a1[k] - r0[k]) * (a1[k] - r0[k]);
                db += (l0[k] - b1[k]) * (l0[k] - b1[k]);
            }
            oka = da <= db;
        } else if (!oka && !okb) {
            /* not expected for a convex polygon; the ear method is always safe */
            uint32_t m = R - L + 1;
            for (i = 0; i < m; i++)
                side[i] = i > 0 && i + 1 < m && flat[(s + L + i) % n];
            for (i = 0; i < m; i++) {
                v[i] = w[L + i];
                flat[i] = (uint8_t)side[i];
            }
            return ear_triangulate(ctx, v, flat, m, tris);
        }
        t[0] = w[L];
        if (oka) {
            t[1] = w[L + 1];
            t[2] = w[R];
            L++;
        } else {
            t[1] = w[R - 1];
            t[2] = w[R];
            R--;
        }
        if (svam__vec_push(ctx, tris, t, 3))
            return svam__nomem(ctx, "csg triangles");
    }
    return SVAM_OK;
}

/* ---- where the result touches itself, and rounding ---------------------------------- */

/* Where the result touches itself (two solids meeting along an edge or at a vertex), an
 * edge carries more than two triangles. Pair its half-edges (preferring triangles of the
 * same input mesh), then give each fan of triangles around a vertex its own copy of the
 * vertex: the mesh becomes 2-manifold with coincident vertices where it touches itself.
 * *outv / *nov grow by the copies; posid (#nov) maps every vertex to the first copy. */
static svam_status split_nonmanifold(svam_ctx *ctx, svam__vec *tris, const svam__vec *prov,
                                     uint32_t **outv, size_t *nov, uint32_t **posid, int *split)
{
    uint32_t *T = (uint32_t *)tris->data;
    size_t ne = tris->len, i, j, k, nv = *nov, extra = 0;
    uint64_t *key = NULL;
    uint32_t *val = NULL, *mate = NULL, *newid = NULL, *first = NULL, *pid = NULL;
    svam__uf uf;
    int nonman = 0;
    svam_status st = SVAM_OK;
    memset(&uf, 0, sizeof uf);
    pid = (uint32_t *)svam__malloc_array(ctx, nv ? nv : 1, sizeof(uint32_t));
    key = (uint64_t *)svam__malloc_array(ctx, ne ? ne : 1, sizeof(uint64_t));
    val = (uint32_t *)svam__malloc_array(ctx, ne ? ne : 1, sizeof(uint32_t));
    mate = (uint32_t *)svam__malloc_array(ctx, ne ? ne : 1, sizeof(uint32_t));
    if (!pid || !key || !val || !mate) {
        st = svam__nomem(ctx, "csg manifold split");
        goto done;
    }
    for (i = 0; i < nv; i++)
        pid[i] = (uint32_t)i;
    for (i = 0; i < ne; i++) {
        uint64_t u = T[i], v = T[3 * (i / 3) + (i % 3 + 1) % 3];
        key[i] = u < v ? (u << 32 | v) << 1 : (v << 32 | u) << 1 | 1;
        val[i] = (uint32_t)i;
    }
    st = svam__radix_sort_u64(ctx, key, val, ne);
    for (i = 0; i < ne && !st; i = j) {
        size_t n0 = 0, n1 = 0;
        for (j = i; j < ne && (key[j] >> 1) == (key[i] >> 1); j++) {
            n0 += !(key[j] & 1);
            n1 += key[j] & 1;
        }
        if (n0 != n1) {
            st = svam__fail(ctx, SVAM_E_INTERNAL, "csg: the result is not closed at the edge of vertices %u-%u",
                            (unsigned)(key[i] >> 33), (unsigned)((key[i] >> 1) & 0xffffffffu));
            break;
        }
        if (j - i > 2)
            nonman = 1;
        for (k = i; k < j; k++) {
            size_t l, pick = j;
            if (key[k] & 1)
                continue;
            for (l = i; l < j; l++) /* same input mesh first */
                if ((key[l] & 1) && val[l] != UINT32_MAX &&
                    (SVAM__VEC_AT(prov, uint32_t, val[l] / 3) >> 31) ==
                        (SVAM__VEC_AT(prov, uint32_t, val[k] / 3) >> 31)) {
                    pick = l;
                    break;
                }
            if (pick == j)
                for (l = i; l < j; l++)
                    if ((key[l] & 1) && val[l] != UINT32_MAX) {
                        pick = l;
                        break;
                    }
            mate[val[k]] = val[pick];
            mate[val[pick]] = val[k];
            val[pick] = UINT32_MAX;
        }
    }
    *split = nonman;
    if (st || !nonman)
        goto done;
    st = svam__uf_init(ctx, &uf, ne);
    newid = (uint32_t *)svam__malloc_array(ctx, ne, sizeof(uint32_t));
    first = (uint32_t *)svam__malloc_array(ctx, nv ? nv : 1, sizeof(uint32_t));
    if (st || !newid || !first) {
        st = svam__nomem(ctx, "csg manifold split");
        goto done;
    }
    for (i = 0; i < ne; i++) {
        uint32_t m = mate[i], c2 = 3 * (m / 3) + (m % 3 + 1) % 3;
        svam__uf_union(&uf, (uint32_t)i, c2); /* corner at T[i] in the mate's triangle */
        newid[i] = UINT32_MAX;
    }
    for (i = 0; i < nv; i++)
        first[i] = UINT32_MAX;
    for (i = 0; i < ne; i++) {
        uint32_t r = svam__uf_find(&uf, (uint32_t)i), v = T[i];
        if (newid[r] == UINT32_MAX) {
            if (first[v] == UINT32_MAX) {
                first[v] = r;
                newid[r] = v;
            } else {
                newid[r] = (uint32_t)(nv + extra++);
            }
        }
    }
    if (extra) {
        uint32_t *ov = (uint32_t *)svam__realloc_array(ctx, *outv, nv + extra, sizeof(uint32_t));
        uint32_t *pp;
        if (!ov) {
            st = svam__nomem(ctx, "csg manifold split");
            goto done;
        }
        *outv = ov;
        pp = (uint32_t *)svam__realloc_array(ctx, pid, nv + extra, sizeof(uint32_t));
        if (!pp) {
            st = svam__nomem(ctx, "csg manifold split");
            goto done;
        }
        pid = pp;
        for (i = 0; i < ne; i++) {
            uint32_t r = svam__uf_find(&uf, (uint32_t)i), id = newid[r];
            if (id >= nv) {
                ov[id] = ov[T[i]];
                pid[id] = T[i];
            }
            T[i] = id;
        }
        *nov = nv + extra;
    }
done:
    if (!st) {
        *posid = pid;
        pid = NULL;
    }
    svam__free(ctx, pid);
    svam__free(ctx, key);
    svam__free(ctx, val);
    svam__free(ctx, mate);
    svam__free(ctx, newid);
    svam__free(ctx, first);
    svam__uf_free(ctx, &uf);
    return st;
}

static svam_status round_result(csg_state *S, const uint32_t *outv, size_t nov,
                                svam__vec *tris, svam__vec *prov, svam_csg_result *out,
                                const double *pt)
{
    svam_ctx *ctx = S->ctx;
    double maxo = 0.0, scale;
    int k, F, e;
    size_t i;
    for (k = 0; k < 3; k++)
        if (fabs(S->origin[k] / S->step) > maxo)
            maxo = fabs(S->origin[k] / S->step);
    frexp(maxo + 65540.0, &e);
    /* The lattice the result is rounded to: as fine as doubles allow, or, for binary STL,
     * coarse enough that every coordinate is a float32 (24-bit significand). */
    F = (S->float_output ? 24 : 52) - e;
    if (F < 0)
        return svam__fail(ctx, SVAM_E_LIMIT, "csg: inputs too far from the origin for their size");
    scale = ldexp(S->step, -F);
    out->mesh.nv = nov;
    out->mesh.nt = tris->len / 3;
    out->mesh.V = (double *)svam__malloc_array(ctx, 3 * (nov ? nov : 1), sizeof(double));
    if (!out->mesh.V)
        return svam__nomem(ctx, "csg result");
    for (i = 0; i < nov; i++)
        for (k = 0; k < 3; k++) {
            int64_t o = (int64_t)(S->origin[k] / S->step);
            int64_t m = (int64_t)llround(ldexp(pt[3 * (size_t)outv[i] + k], F));
            out->mesh.V[3 * i + k] = (double)(o * ((int64_t)1 << F) + m) * scale;
        }
    out->mesh.T = (uint32_t *)svam__vec_release(tris);
    out->tri_face = (uint32_t *)svam__malloc_array(ctx, out->mesh.nt ? out->mesh.nt : 1, sizeof(uint32_t));
    out->tri_source = (uint8_t *)svam__malloc_array(ctx, out->mesh.nt ? out->mesh.nt : 1, 1);
    if (!out->tri_face || !out->tri_source || (!out->mesh.T && out->mesh.nt))
        return svam__nomem(ctx, "csg result");
    for (i = 0; i < out->mesh.nt; i++) {
        uint32_t pv = SVAM__VEC_AT(prov, uint32_t, i);
        out->tri_source[i] = (uint8_t)(pv >> 31);
        out->tri_face[i] = pv & 0x7fffffffu;
    }
    return SVAM_OK;
}

svam_status svam__csg_output(csg_state *S, svam_csg_result *out)
{
    svam_ctx *ctx = S->ctx;
    outb O;
    size_t nverts = S->verts.len, i, nk = 0, nused = 0, nov = 0;
    uint32_t *kept = NULL, *used = NULL, *outid = NULL, *outv = NULL, *posid = NULL;
    svam__vec insv, tris, prov, pv, pf;
    strip_tmp stmp;
    svam_status st = SVAM_OK;
    memset(&O, 0, sizeof O);
    O.S = S;
    svam__vec_init(&insv, sizeof(ins));
    svam__vec_init(&tris, sizeof(uint32_t));
    svam__vec_init(&prov, sizeof(uint32_t));
    svam__vec_init(&pv, sizeof(uint32_t));
    svam__vec_init(&pf, sizeof(uint8_t));
    svam__vec_init(&stmp.side, sizeof(int32_t));
    svam__vec_init(&stmp.cc, sizeof(int32_t));
    svam__vec_init(&stmp.w, sizeof(uint32_t));
    O.canon = (uint32_t *)svam__malloc_array(ctx, nverts ? nverts : 1, sizeof(uint32_t));
    O.pt = (double *)svam__malloc_array(ctx, 3 * (nverts ? nverts : 1), sizeof(double));
    kept = (uint32_t *)svam__malloc_array(ctx, S->frags.len ? S->frags.len : 1, sizeof(uint32_t));
    used = (uint32_t *)svam__malloc_array(ctx, nverts ? nverts : 1, sizeof(uint32_t));
    outid = (uint32_t *)svam__malloc_array(ctx, nverts ? nverts : 1, sizeof(uint32_t));
    outv = (uint32_t *)svam__malloc_array(ctx, nverts ? nverts : 1, sizeof(uint32_t));
    if (!O.canon || !O.pt || !kept || !used || !outid || !outv) {
        st = svam__nomem(ctx, "csg output");
        goto done;
    }
    for (i = 0; i < nverts; i++) {
        O.canon[i] = UINT32_MAX;
        outid[i] = UINT32_MAX;
    }
    for (i = 0; i < S->frags.len; i++) {
        const csg_frag *f = &SVAM__VEC_AT(&S->frags, csg_frag, i);
        uint32_t j;
        if (!f->keep)
            continue;
        kept[nk++] = (uint32_t)i;
        for (j = 0; j < f->n; j++) {
            uint32_t vid = (uint32_t)svam__csg_fe(S, f, j).vid;
            if (O.canon[vid] == UINT32_MAX) {
                O.canon[vid] = vid;
                used[nused++] = vid;
                svam__vtx_point(&SVAM__VEC_AT(&S->verts, svam__vtx, vid),
                                (const svam__plane *)S->planes.data, O.pt + 3 * (size_t)vid);
            }
        }
    }
    {
        /* increasing vertex id: the weld keeps the lowest id of each point */
        size_t w = 0;
        for (i = 0; i < nverts; i++)
            if (O.canon[i] != UINT32_MAX)
                used[w++] = (uint32_t)i;
    }
    st = weld(&O, used, nused);
    if (!st)
        st = svam__progress(ctx, "csg", 0.8);
    if (!st)
        st = find_tjunctions(&O, kept, nk, &insv);
    if (st)
        goto done;
    if (insv.len > 1)
        qsort(insv.data, insv.len, sizeof(ins), cmp_ins);
    st = svam__progress(ctx, "csg", 0.85);
    if (st)
        goto done;
    /* polygons with their inserted vertices, then triangles */
    {
        size_t r = 0, k;
        const ins *IN = (const ins *)insv.data;
        for (k = 0; k < nk && !st; k++) {
            const csg_frag *f = &SVAM__VEC_AT(&S->frags, csg_frag, kept[k]);
            uint32_t e, n0 = (uint32_t)f->n;
            size_t before = tris.len, t;
            pv.len = pf.len = 0;
            /* edge e goes from v_{e-1} to v_e: emit v_{e-1}, the inserted points, then v_e
               comes as the start of edge e+1 */
            for (e = 0; e < n0 && !st; e++) {
                uint32_t u = O.canon[svam__csg_fe(S, f, (e + n0 - 1) % n0).vid];
                uint8_t zero = 0, one = 1;
                if (svam__vec_push(ctx, &pv, &u, 1) || svam__vec_push(ctx, &pf, &zero, 1)) {
                    st = svam__nomem(ctx, "csg polygons");
                    break;
                }
                while (r < insv.len && IN[r].poly == k && IN[r].edge == e) {
                    if (svam__vec_push(ctx, &pv, &IN[r].v, 1) || svam__vec_push(ctx, &pf, &one, 1)) {
                        st = svam__nomem(ctx, "csg polygons");
                        break;
                    }
                    r++;
                }
            }
            if (st)
                break;
            if (f->keep < 0) {
                size_t a = 0, b = pv.len - 1;
                uint32_t *vv = (uint32_t *)pv.data;
                uint8_t *ff = (uint8_t *)pf.data;
                while (a < b) {
                    uint32_t tv = vv[a];
                    uint8_t tf = ff[a];
                    vv[a] = vv[b];
                    ff[a] = ff[b];
                    vv[b] = tv;
                    ff[b] = tf;
                    a++;
                    b--;
                }
            }
            st = strip_triangulate(ctx, (uint32_t *)pv.data, (uint8_t *)pf.data, (uint32_t)pv.len, O.pt,
                                   &stmp, &tris);
            for (t = before / 3; t < tris.len / 3 && !st; t++) {
                uint32_t p = f->tri | ((uint32_t)f->mesh << 31);
                if (svam__vec_push(ctx, &prov, &p, 1))
                    st = svam__nomem(ctx, "csg provenance");
            }
        }
    }
    if (st)
        goto done;
    /* compact vertices in order of first use */
    for (i = 0; i < tris.len; i++) {
        uint32_t *tv = &SVAM__VEC_AT(&tris, uint32_t, i);
        if (outid[*tv] == UINT32_MAX) {
            outid[*tv] = (uint32_t)nov;
            outv[nov++] = *tv;
        }
        *tv = outid[*tv];
    }
    st = svam__progress(ctx, "csg", 0.9);
    if (!st)
        st = split_nonmanifold(ctx, &tris, &prov, &outv, &nov, &posid, &S->split_touching);
    if (!st)
        st = svam__progress(ctx, "csg", 0.92);
    if (!st)
        st = round_result(S, outv, nov, &tris, &prov, out, O.pt);
    if (!st && out->mesh.nt)
        st = svam__progress(ctx, "csg", 0.95);
done:
    svam__free(ctx, O.canon);
    svam__free(ctx, O.pt);
    svam__free(ctx, kept);
    svam__free(ctx, used);
    svam__free(ctx, outid);
    svam__vec_free(ctx, &insv);
    svam__vec_free(ctx, &tris);
    svam__vec_free(ctx, &prov);
    svam__vec_free(ctx, &pv);
    svam__vec_free(ctx, &pf);
    svam__vec_free(ctx, &stmp.side);
    svam__vec_free(ctx, &stmp.cc);
    svam__vec_free(ctx, &stmp.w);
    /* the check's arrays reuse what the construction no longer needs */
    if (!st && out->mesh.nt) {
        svam__csg_release_scratch(S);
        st = svam__csg_check_result(S, out, outv, posid);
    }
    svam__free(ctx, outv);
    svam__free(ctx, posid);
    return st;
}
