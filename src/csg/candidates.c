/* csg/candidates.c — which triangles can meet: candidate pairs of the two inputs (a BVH
 * over the smaller mesh's boxes), and the triangles of one input that snapping may have
 * made cross (thin triangles, coincident sheets, vertex fans that are no longer stars),
 * each tested exactly.
 * Based on: bounding-volume hierarchies for the broad phase; the star test of a vertex
 * fan (a fan whose triangles all face one way along an axis and turn around the vertex
 * once cannot self-intersect), decided with exact integer orientations. */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdlib.h>

/* ---- candidate pairs ---------------------------------------------------------------- */

typedef struct pair_acc {
    csg_state *S;
    svam__vec pairs; /* uint32 pairs (a, b) */
} pair_acc;

static svam_status on_pair(void *user, uint32_t i, uint32_t j)
{
    pair_acc *pa = (pair_acc *)user;
    uint32_t p[2];
    p[0] = i;
    p[1] = j;
    return svam__vec_push(pa->S->ctx, &pa->pairs, p, 2);
}

static svam_status build_boxes(csg_state *S, int mi, double **out)
{
    csg_mesh *M = &S->m[mi];
    double *bx = (double *)svam__malloc_array(S->ctx, 6 * (M->nt ? M->nt : 1), sizeof(double));
    size_t t;
    int k;
    if (!bx)
        return svam__nomem(S->ctx, "csg boxes");
    for (t = 0; t < M->nt; t++)
        for (k = 0; k < 6; k++)
            bx[6 * t + k] = (double)M->box[6 * t + k];
    *out = bx;
    return SVAM_OK;
}

static svam_status csr_from_pairs(csg_state *S, const uint32_t *pr, size_t np, int side)
{
    int other = 1 - side;
    size_t nt = S->m[side].nt, i;
    uint32_t *off = (uint32_t *)svam__calloc(S->ctx, nt + 1, sizeof(uint32_t));
    uint32_t *lst = (uint32_t *)svam__malloc_array(S->ctx, np ? np : 1, sizeof(uint32_t));
    if (!off || !lst) {
        svam__free(S->ctx, off);
        svam__free(S->ctx, lst);
        return svam__nomem(S->ctx, "csg candidates");
    }
    for (i = 0; i < np; i++)
        off[pr[2 * i + side] + 1]++;
    for (i = 0; i < nt; i++)
        off[i + 1] += off[i];
    for (i = 0; i < np; i++)
        lst[off[pr[2 * i + side]]++] = pr[2 * i + other];
    for (i = nt; i > 0; i--)
        off[i] = off[i - 1];
    off[0] = 0;
    S->coff[side] = off;
    S->cand[side] = lst;
    return SVAM_OK;
}

/* Does triangle s (mesh ms) reach into the interior of triangle t (mesh mt)? 0 when
 * exactly not: s's vertices not shared with t lie strictly on one side of t's plane, or
 * t's unshared vertices strictly on one side of s's plane (shared = same snapped point). */
int svam__csg_reaches(const csg_state *S, int mt, uint32_t t, int ms, uint32_t s)
{
    const csg_mesh *M = &S->m[mt], *O = &S->m[ms];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    uint32_t it[3], is[3];
    int j, k, pass;
    if (M->sup[t] < 0 || O->sup[s] < 0)
        return 0;
    for (j = 0; j < 3; j++) {
        it[j] = S->vmap[S->vbase[mt] + M->T[3 * t + j]];
        is[j] = S->vmap[S->vbase[ms] + O->T[3 * s + j]];
    }
    for (pass = 0; pass < 2; pass++) {
        const csg_mesh *X = pass ? O : M, *Y = pass ? M : O;
        uint32_t x = pass ? s : t, y = pass ? t : s;
        const uint32_t *ix = pass ? is : it, *iy = pass ? it : is;
        int lt = 0, gt = 0, zns = 0, nns = 0;
        for (j = 0; j < 3; j++) {
            int shared = 0;
            int64_t v;
            for (k = 0; k < 3; k++)
                shared |= iy[j] == ix[k];
            if (shared)
                continue;
            nns++;
            v = svam__csg_plane_at(&pl[X->sup[x]], Y->P + 3 * Y->T[3 * y + j]);
            lt |= v < 0;
            gt |= v > 0;
            zns += v == 0;
        }
        if (nns > 0 && zns == 0 && (!lt || !gt))
            return 0;
        if (nns == 1 && zns == 1) {
            /* coplanar neighbours across a shared edge: apart when y's third vertex is
               outside x across that edge */
            int e;
            for (e = 0; e < 3; e++) {
                /* bnd[e] of x is the edge (corner (e+2)%3 -> corner e) */
                uint32_t a0 = ix[(e + 2) % 3], a1 = ix[e];
                int sa = 0, sb = 0;
                for (k = 0; k < 3; k++) {
                    sa |= iy[k] == a0;
                    sb |= iy[k] == a1;
                }
                if (sa && sb) {
                    svam__plane E;
                    svam__csg_edge_plane(S, pass ? ms : mt, x, e, &E);
                    for (k = 0; k < 3; k++)
                        if (iy[k] != a0 && iy[k] != a1 &&
                            svam__csg_plane_at(&E, Y->P + 3 * Y->T[3 * y + k]) > 0)
                            return 0;
                }
            }
        }
    }
    return 1;
}

typedef struct self_acc {
    csg_state *S;
    int mi;
    uint32_t t;
    svam__vec pairs;
} self_acc;

static svam_status on_self_pair(void *user, uint32_t i, uint32_t j)
{
    self_acc *sa = (self_acc *)user;
    uint32_t p[4];
    if (!svam__csg_reaches(sa->S, sa->mi, i, sa->mi, j) && !svam__csg_reaches(sa->S, sa->mi, j, sa->mi, i))
        return SVAM_OK;
    p[0] = i;
    p[1] = j;
    p[2] = j;
    p[3] = i;
    return svam__vec_push(sa->S->ctx, &sa->pairs, p, 4);
}

static svam_status on_self_hit(void *user, uint32_t j)
{
    self_acc *sa = (self_acc *)user;
    uint32_t p[4];
    if (j == sa->t || (!svam__csg_reaches(sa->S, sa->mi, sa->t, sa->mi, j) &&
                       !svam__csg_reaches(sa->S, sa->mi, j, sa->mi, sa->t)))
        return SVAM_OK;
    p[0] = sa->t;
    p[1] = j;
    p[2] = j;
    p[3] = sa->t;
    return svam__vec_push(sa->S->ctx, &sa->pairs, p, 4);
}

/* Quantised key of a support plane up to orientation (unit normal to 2^-24, offset to
 * 1/256 step; the lowest bit: the normal was turned to make its largest component
 * positive). Equal planes get equal keys except at a quantum's edge (rare: the pair is
 * then left to the thorough rerun). */
static uint64_t plane_key(const svam__plane *p)
{
    double inv = 1.0 / sqrt(p->a * p->a + p->b * p->b + p->c * p->c), c[4];
    uint64_t h = 0;
    int k, big = 0, flip;
    c[0] = p->a;
    c[1] = p->b;
    c[2] = p->c;
    c[3] = p->d;
    for (k = 1; k < 3; k++)
        if (fabs(c[k]) > fabs(c[big]))
            big = k;
    flip = c[big] < 0;
    for (k = 0; k < 4; k++) {
        double q = (flip ? -c[k] : c[k]) * inv * (k < 3 ? 16777216.0 : 256.0);
        h = (h ^ (uint64_t)(int64_t)q) * 0x9e3779b97f4a7c15ULL;
        h ^= h >> 29;
    }
    return (h & ~(uint64_t)1) | (uint64_t)flip;
}

/* Faces of one input that snapping puts on one plane facing opposite ways (the bottoms of
 * a box, of a cavity in it and of an island in that, closer than a step): the sheets the
 * fast search would not pair (neither thin nor edge neighbours). One representative per
 * plane and orientation in a hash table; a triangle finding one of the other orientation
 * on its plane (exactly: its corners on that plane) is at risk, and so is that one. The
 * sheet's triangles seen before the other orientation appeared stay unmarked, but the
 * marked ones around them pair with them. */
static svam_status mark_coincident_sheets(csg_state *S, int mi, uint8_t *risky)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    size_t nt = M->nt, size = 16, t, h;
    uint64_t *key = (uint64_t *)svam__malloc_array(S->ctx, nt ? nt : 1, sizeof(uint64_t));
    uint32_t *slot;
    while (size < 2 * nt)
        size *= 2;
    slot = (uint32_t *)svam__malloc_array(S->ctx, size, sizeof(uint32_t));
    if (!key || !slot) {
        svam__free(S->ctx, key);
        svam__free(S->ctx, slot);
        return svam__nomem(S->ctx, "csg coincident sheets");
    }
    for (h = 0; h < size; h++)
        slot[h] = UINT32_MAX;
    for (t = 0; t < nt; t++) {
        size_t own = SIZE_MAX, other = SIZE_MAX;
        int j;
        if (M->sup[t] < 0)
            continue;
        key[t] = plane_key(&pl[M->sup[t]]);
        /* both orientations hash to the same run (the bit is not part of the index) */
        for (h = (size_t)(key[t] >> 1) & (size - 1); slot[h] != UINT32_MAX; h = (h + 1) & (size - 1)) {
            if (key[slot[h]] == key[t])
                own = h;
            else if (key[slot[h]] == (key[t] ^ 1))
                other = h;
        }
        if (own == SIZE_MAX)
            slot[h] = (uint32_t)t;
        if (other == SIZE_MAX)
            continue;
        for (j = 0; j < 3; j++)
            if (svam__csg_plane_at(&pl[M->sup[slot[other]]], M->P + 3 * M->T[3 * t + j]) != 0)
                break;
        if (j == 3)
            risky[t] = risky[slot[other]] = 1;
    }
    svam__free(S->ctx, key);
    svam__free(S->ctx, slot);
    return SVAM_OK;
}

/* Where the corners of t1 not shared with t0 (rec: snapped vertex records per corner) lie
 * on t0's plane, exactly: 0 strictly on one side (t1 meets the plane only in what they
 * share, so they are apart), 1 on both sides, 2 on one side or on it. */
static int plane_class(const csg_state *S, int mi, uint32_t t0, uint32_t t1, const uint32_t *rec)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    int lt = 0, gt = 0, zero = 0, q;
    for (q = 0; q < 3; q++) {
        uint32_t w = rec[3 * t1 + q];
        int64_t v;
        if (w == rec[3 * t0] || w == rec[3 * t0 + 1] || w == rec[3 * t0 + 2])
            continue;
        v = svam__csg_plane_at(&pl[M->sup[t0]], M->P + 3 * M->T[3 * t1 + q]);
        lt |= v < 0;
        gt |= v > 0;
        zero |= v == 0;
    }
    return lt && gt ? 1 : zero || !(lt || gt) ? 2 : 0;
}

/* t0 and t1 share exactly the vertex record of t0's corner c, and t1's other corners are
 * on t0's plane or on one side of it: t1 meets the plane in the hull of that vertex and
 * its corners Z on the plane. Apart when Z is beyond the line of an edge of t0 through
 * the vertex (its edge plane, positive) or on that line but on the far side of the
 * vertex from the edge. Exact. */
static int line_apart(const csg_state *S, int mi, uint32_t t0, int c, uint32_t t1,
                      const uint32_t *rec)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    const int64_t *v = M->P + 3 * M->T[3 * t0 + c], *z[2];
    int nz = 0, q, pass, i;
    for (q = 0; q < 3; q++) {
        const int64_t *w = M->P + 3 * M->T[3 * t1 + q];
        if (rec[3 * t1 + q] != rec[3 * t0 + c] && svam__csg_plane_at(&pl[M->sup[t0]], w) == 0)
            z[nz++] = w;
    }
    for (pass = 0; pass < 2; pass++) {
        /* bnd slot j is the edge from corner (j+2)%3 to corner j */
        int j = pass ? (c + 1) % 3 : c, far = pass ? (c + 1) % 3 : (c + 2) % 3;
        const int64_t *u = M->P + 3 * M->T[3 * t0 + far];
        svam__plane E;
        svam__csg_edge_plane(S, mi, t0, j, &E);
        for (i = 0; i < nz; i++) {
            int64_t e = svam__csg_plane_at(&E, z[i]), dot = 0;
            int k;
            if (e > 0)
                continue;
            for (k = 0; k < 3 && e == 0; k++)
                dot += (z[i][k] - v[k]) * (u[k] - v[k]);
            if (e < 0 || dot >= 0)
                break;
        }
        if (i == nz)
            return 1;
    }
    return 0;
}

/* Do t0 and t1, sharing one vertex record or more, meet beyond what they share? 0 when
 * exactly not (for an edge or more: reaches). */
static int fan_pair_meets(const csg_state *S, int mi, uint32_t t0, uint32_t t1, const uint32_t *rec)
{
    int c01 = plane_class(S, mi, t0, t1, rec), c10, c0 = -1, c1 = -1, j, k, n = 0;
    if (c01 == 0 || (c10 = plane_class(S, mi, t1, t0, rec)) == 0)
        return 0;
    for (j = 0; j < 3; j++)
        for (k = 0; k < 3; k++)
            if (rec[3 * t0 + j] == rec[3 * t1 + k]) {
                c0 = j;
                c1 = k;
                n++;
            }
    if (n == 1 && ((c01 == 2 && line_apart(S, mi, t0, c0, t1, rec)) ||
                   (c10 == 2 && line_apart(S, mi, t1, c1, t0, rec))))
        return 0;
    return svam__csg_reaches(S, mi, t0, mi, t1) || svam__csg_reaches(S, mi, t1, mi, t0);
}

/* Per vertex record, whether its fan is a proper star seen along a coordinate axis d:
 * every triangle around it has a normal component of one strict sign along d, and the
 * wedges around the vertex turn around it once (a ray from it, along the axis after d,
 * is in exactly one wedge, counted half-open). The projection is then one-to-one on each
 * triangle and the wedges' images meet only on common edges, so no two triangles of the
 * fan meet beyond what they share. The wedges close into cycles around every vertex of a
 * closed, balanced input (checked in check_input), and a vertex record where snapping
 * merged vertices holds several cycles, so turns twice or more. Accumulated triangle by
 * triangle: sg[r] has bit 2d for a positive component along d, bit 2d+1 for a negative
 * one, both for a zero one (the axis is then unusable), bit 6 for a degenerate triangle;
 * cr[3r+d] counts the wedges holding the ray (saturating at 2). Exact. */
static void star_accumulate(const csg_state *S, int mi, const uint32_t *rec, uint8_t *sg,
                            uint8_t *cr)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    size_t t;
    int c, d;
    for (t = 0; t < M->nt; t++) {
        const svam__plane *n;
        if (M->sup[t] < 0) {
            for (c = 0; c < 3; c++)
                sg[rec[3 * t + c]] |= 64;
            continue;
        }
        n = &pl[M->sup[t]];
        for (c = 0; c < 3; c++) {
            uint32_t r = rec[3 * t + c];
            const int64_t *v = M->P + 3 * M->T[3 * t + c], *pa = M->P + 3 * M->T[3 * t + (c + 1) % 3],
                          *pb = M->P + 3 * M->T[3 * t + (c + 2) % 3];
            for (d = 0; d < 3; d++) {
                double nd = (&n->a)[d];
                int w = (d + 2) % 3, in;
                int64_t aw = pa[w] - v[w], bw = pb[w] - v[w];
                if (!(nd > 0)) {
                    sg[r] |= (uint8_t)(nd < 0 ? 2 << (2 * d) : 3 << (2 * d));
                    /* turning clockwise in the projection: the wedge runs from b to a */
                    in = bw <= 0 && aw > 0;
                } else {
                    sg[r] |= (uint8_t)(1 << (2 * d));
                    in = aw <= 0 && bw > 0;
                }
                if (in && cr[3 * (size_t)r + d] < 2)
                    cr[3 * (size_t)r + d]++;
            }
        }
    }
}

/* Is record r's fan a proper star (star_accumulate)? */
static int star_ok(const uint8_t *sg, const uint8_t *cr, size_t r)
{
    int d;
    if (sg[r] & 64)
        return 0;
    for (d = 0; d < 3; d++) {
        int b = (sg[r] >> (2 * d)) & 3;
        if ((b == 1 || b == 2) && cr[3 * r + d] == 1)
            return 1;
    }
    return 0;
}

/* Snapping can make triangles that share a vertex or an edge (after snapping: the same
 * vertex record) cross each other: a fold, or a fan folded over itself at a vertex where
 * the surface is nearly flat. Fans that are proper stars (star_accumulate: nearly every
 * vertex) are apart as a whole; in the others every pair is tested exactly
 * (fan_pair_meets), once, from the fan of the lowest record it shares, and both of a
 * meeting pair are at risk. This covers every pair with a common snapped vertex, however
 * thin or fat. Without checked inputs the fans may not close, and every pair is tested. */
static svam_status mark_fan_pairs(csg_state *S, int mi, uint8_t *risky)
{
    const csg_mesh *M = &S->m[mi];
    size_t nt = M->nt, nr = S->norig, t, r;
    uint32_t *rec = (uint32_t *)svam__malloc_array(S->ctx, 3 * (nt ? nt : 1), sizeof(uint32_t));
    uint32_t *off = (uint32_t *)svam__calloc(S->ctx, nr + 2, sizeof(uint32_t));
    uint32_t *fan = NULL;
    uint8_t *sg = (uint8_t *)svam__calloc(S->ctx, nr ? nr : 1, 1);
    uint8_t *cr = (uint8_t *)svam__calloc(S->ctx, 3 * (nr ? nr : 1), 1);
    svam_status st = SVAM_OK;
    int j;
    if (!rec || !off || !sg || !cr) {
        st = svam__nomem(S->ctx, "csg fans");
        goto done;
    }
    for (t = 0; t < 3 * nt; t++)
        rec[t] = S->vmap[S->vbase[mi] + M->T[t]];
    star_accumulate(S, mi, rec, sg, cr);
    /* the fans of the other records, as lists: fan of r is fan[off[r] .. off[r+1]) */
    for (r = 0; r < nr; r++)
        sg[r] = (uint8_t)(S->inputs_checked && star_ok(sg, cr, r));
    for (t = 0; t < nt; t++)
        for (j = 0; j < 3 && M->sup[t] >= 0; j++)
            if (!sg[rec[3 * t + j]])
                off[rec[3 * t + j] + 2]++;
    for (r = 0; r < nr; r++)
        off[r + 2] += off[r + 1];
    fan = (uint32_t *)svam__malloc_array(S->ctx, off[nr + 1] ? off[nr + 1] : 1, sizeof(uint32_t));
    if (!fan) {
        st = svam__nomem(S->ctx, "csg fans");
        goto done;
    }
    for (t = 0; t < nt; t++)
        for (j = 0; j < 3 && M->sup[t] >= 0; j++)
            if (!sg[rec[3 * t + j]])
                fan[off[rec[3 * t + j] + 1]++] = (uint32_t)t;
    for (r = 0; r < nr; r++) {
        uint32_t a, b;
        for (a = off[r]; a < off[r + 1]; a++)
            for (b = a + 1; b < off[r + 1]; b++) {
                uint32_t t0 = fan[a], t1 = fan[b], low = (uint32_t)r;
                int k;
                if (t0 == t1 || (risky[t0] && risky[t1]))
                    continue;
                /* visit the pair from its lowest shared record only */
                for (j = 0; j < 3; j++)
                    for (k = 0; k < 3; k++)
                        if (rec[3 * t0 + j] == rec[3 * t1 + k] && rec[3 * t0 + j] < low)
                            low = rec[3 * t0 + j];
                if (low != r)
                    continue;
                if (!fan_pair_meets(S, mi, t0, t1, rec))
                    continue;
                /* a fold: whatever crosses one of them near it may cross its neighbours too */
                risky[t0] = risky[t1] = 1;
            }
    }
done:
    svam__free(S->ctx, rec);
    svam__free(S->ctx, off);
    svam__free(S->ctx, fan);
    svam__free(S->ctx, sg);
    svam__free(S->ctx, cr);
    return st;
}

/* Snapping moves vertices by up to about a step, so it can fold thin triangles and make
 * touching or very close parts of one input cross. Triangles at risk: thin ones (height
 * under 4 steps), those meeting a triangle they share a vertex or an edge with
 * (mark_fan_pairs: coincident faces of touching shells, folds) and coincident opposite
 * sheets (mark_coincident_sheets); each is paired with every triangle of its own mesh
 * near it that reaches into it, so the BSPs resolve the self-intersections and the winding numbers decide.
 * Result: CSR soff/scand. */
static svam_status find_self_candidates(csg_state *S, int mi)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    svam__bvh tree;
    self_acc sa;
    svam_status st = SVAM_OK;
    size_t nt = M->nt, i, np, nrisky = 0;
    uint32_t *off = NULL, *lst = NULL;
    uint8_t *risky = NULL;
    double *bx = NULL;
    const uint32_t *pr;
    memset(&tree, 0, sizeof tree);
    sa.S = S;
    sa.mi = mi;
    svam__vec_init(&sa.pairs, sizeof(uint32_t));
    risky = (uint8_t *)svam__calloc(S->ctx, nt ? nt : 1, 1);
    if (!risky)
        st = svam__nomem(S->ctx, "csg self candidates");
    for (i = 0; i < nt && !st; i++) {
        const svam__plane *n;
        double l2 = 0.0, a2;
        int j, k;
        if (M->sup[i] < 0)
            continue;
        n = &pl[M->sup[i]];
        a2 = n->a * n->a + n->b * n->b + n->c * n->c; /* (2 area)^2 */
        for (j = 0; j < 3; j++) {
            const int64_t *p = M->P + 3 * M->T[3 * i + j], *q = M->P + 3 * M->T[3 * i + (j + 1) % 3];
            double d2 = 0.0;
            for (k = 0; k < 3; k++)
                d2 += (double)(q[k] - p[k]) * (double)(q[k] - p[k]);
            if (d2 > l2)
                l2 = d2;
        }
        if (a2 < 16.0 * l2) /* height = 2 area / longest edge < 4 steps */
            risky[i] = 1;
    }
    if (!st)
        st = mark_coincident_sheets(S, mi, risky);
    if (!st && !S->thorough)
        st = mark_fan_pairs(S, mi, risky);
    for (i = 0; i < nt; i++)
        nrisky += risky ? risky[i] : 0;
    if (!st && nt && (nrisky || S->thorough))
        st = build_boxes(S, mi, &bx);
    if (!st && bx)
        st = svam__bvh_build(S->ctx, bx, nt, &tree);
    if (!st && nt && S->thorough) {
        st = svam__bvh_self_pairs(S->ctx, &tree, on_self_pair, &sa);
        nrisky = 0;
    }
    for (i = 0; i < nt && !st && nrisky; i++) {
        double q[6];
        int k;
        if (!risky[i])
            continue;
        for (k = 0; k < 3; k++) {
            q[k] = bx[6 * i + k] - 2.0;
            q[3 + k] = bx[6 * i + 3 + k] + 2.0;
        }
        sa.t = (uint32_t)i;
        st = svam__csg_bvh_query(S->ctx, &tree, q, on_self_hit, &sa);
    }
    np = sa.pairs.len / 2;
    pr = (const uint32_t *)sa.pairs.data;
    if (!st) {
        off = (uint32_t *)svam__calloc(S->ctx, nt + 1, sizeof(uint32_t));
        lst = (uint32_t *)svam__malloc_array(S->ctx, np ? np : 1, sizeof(uint32_t));
        if (!off || !lst)
            st = svam__nomem(S->ctx, "csg self candidates");
    }
    if (!st) {
        for (i = 0; i < np; i++)
            off[pr[2 * i] + 1]++;
        for (i = 0; i < nt; i++)
            off[i + 1] += off[i];
        for (i = 0; i < np; i++)
            lst[off[pr[2 * i]]++] = pr[2 * i + 1];
        for (i = nt; i > 0; i--)
            off[i] = off[i - 1];
        off[0] = 0;
        S->soff[mi] = off;
        S->scand[mi] = lst;
        off = NULL;
        lst = NULL;
    }
    svam__free(S->ctx, off);
    svam__free(S->ctx, lst);
    svam__free(S->ctx, risky);
    svam__free(S->ctx, bx);
    svam__bvh_free(S->ctx, &tree);
    svam__vec_free(S->ctx, &sa.pairs);
    return st;
}

typedef struct query_acc {
    pair_acc *pa;
    uint32_t q;    /* querying triangle (of the larger mesh) */
    int qside;     /* which mesh it belongs to */
} query_acc;

static svam_status on_hit(void *user, uint32_t i)
{
    query_acc *qa = (query_acc *)user;
    return qa->qside == 0 ? on_pair(qa->pa, qa->q, i) : on_pair(qa->pa, i, qa->q);
}

/* Pairs of triangles (one of A, one of B) with overlapping closed integer boxes: a tree
 * over the smaller mesh, queried with each triangle of the larger one that overlaps the
 * smaller mesh's box (the larger mesh's boxes are converted one query at a time: most of
 * its triangles are usually far from the other mesh). */
svam_status svam__csg_find_candidates(csg_state *S)
{
    double *bx = NULL, all[6];
    svam__bvh tree;
    pair_acc pa;
    svam_status st;
    int small = S->m[0].nt <= S->m[1].nt ? 0 : 1, big = 1 - small, k;
    size_t t;
    memset(&tree, 0, sizeof tree);
    pa.S = S;
    svam__vec_init(&pa.pairs, sizeof(uint32_t));
    st = build_boxes(S, small, &bx);
    if (!st && S->m[0].nt && S->m[1].nt) {
        st = svam__bvh_build(S->ctx, bx, S->m[small].nt, &tree);
        for (k = 0; k < 3; k++) {
            all[k] = HUGE_VAL;
            all[3 + k] = -HUGE_VAL;
        }
        for (t = 0; t < S->m[small].nt; t++)
            for (k = 0; k < 3; k++) {
                if (bx[6 * t + k] < all[k])
                    all[k] = bx[6 * t + k];
                if (bx[6 * t + 3 + k] > all[3 + k])
                    all[3 + k] = bx[6 * t + 3 + k];
            }
        for (t = 0; t < S->m[big].nt && !st; t++) {
            const int32_t *ib = S->m[big].box + 6 * t;
            double q[6];
            query_acc qa;
            if (ib[0] > all[3] || ib[3] < all[0] || ib[1] > all[4] || ib[4] < all[1] ||
                ib[2] > all[5] || ib[5] < all[2])
                continue;
            for (k = 0; k < 6; k++)
                q[k] = (double)ib[k];
            qa.pa = &pa;
            qa.q = (uint32_t)t;
            qa.qside = big;
            st = svam__csg_bvh_query(S->ctx, &tree, q, on_hit, &qa);
        }
    }
    svam__bvh_free(S->ctx, &tree);
    svam__free(S->ctx, bx);
    if (!st)
        st = csr_from_pairs(S, (const uint32_t *)pa.pairs.data, pa.pairs.len / 2, 0);
    if (!st)
        st = csr_from_pairs(S, (const uint32_t *)pa.pairs.data, pa.pairs.len / 2, 1);
    svam__vec_free(S->ctx, &pa.pairs);
    if (!st)
        st = svam__progress(S->ctx, "csg", 0.07);
    if (!st)
        st = find_self_candidates(S, 0);
    if (!st)
        st = find_self_candidates(S, 1);
    return st;
}
