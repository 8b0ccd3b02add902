/* csg/check.c — the result's exact check before it is returned: every edge used once in
 * each direction, no rounded triangle degenerate, and no two triangles crossing: rounded
 * ones against everything near them, unchanged pieces of one input against each other,
 * all pairs found in one uniform grid of cells about the median triangle size (a tree
 * over the few boxes too big for it), each pair through cheap exact certificates (by
 * what the two share: an edge, a vertex, nothing) before the full exact test.
 * Based on: the exact improper triangle-pair test of svam/predicates.h; filtered
 * orientation tests (Shewchuk 1997) as certificates. */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include "svam/mesh.h"
#include "svam/predicates.h"
#include <math.h>
#include <stdlib.h>

/* Every directed edge once and its reverse once: closed, oriented, edge-manifold. */
static svam_status check_edges(svam_ctx *ctx, const svam_mesh *m)
{
    size_t ne = 3 * m->nt, i;
    uint64_t *key = (uint64_t *)svam__malloc_array(ctx, ne, sizeof(uint64_t));
    uint32_t *val = (uint32_t *)svam__malloc_array(ctx, ne, sizeof(uint32_t));
    svam_status st = SVAM_OK;
    if (!key || !val) {
        st = svam__nomem(ctx, "csg check");
        goto done;
    }
    for (i = 0; i < ne; i++) {
        uint64_t u = m->T[i], v = m->T[3 * (i / 3) + (i % 3 + 1) % 3];
        key[i] = u < v ? (u << 32 | v) << 1 : (v << 32 | u) << 1 | 1;
        val[i] = (uint32_t)i;
    }
    st = svam__radix_sort_u64(ctx, key, val, ne);
    if (st)
        goto done;
    for (i = 0; i < ne && !st; i += 2) {
        if (i + 1 >= ne || (key[i] >> 1) != (key[i + 1] >> 1) || (key[i] & 1) == (key[i + 1] & 1) ||
            (i + 2 < ne && (key[i + 2] >> 1) == (key[i] >> 1)))
            st = svam__fail(ctx, (i + 2 < ne && (key[i + 2] >> 1) == (key[i] >> 1)) ? SVAM_E_GEOMETRY : SVAM_E_INTERNAL,
                            "csg: the result %s at the edge of vertices %u-%u (triangle %u)",
                            (i + 2 < ne && (key[i + 2] >> 1) == (key[i] >> 1))
                                ? "touches itself (non-manifold edge: the solids meet along an edge)"
                                : "is not closed and oriented",
                            (unsigned)(key[i] >> 33), (unsigned)((key[i] >> 1) & 0xffffffffu),
                            (unsigned)(val[i] / 3));
    }
done:
    svam__free(ctx, key);
    svam__free(ctx, val);
    return st;
}


/* The plane of a triangle (o, p, q) for filtered orientation tests: the normal
 * n = (p - o) × (q - o) in doubles and, per component, the sum of the absolute values of
 * the two products forming it (the error bound's permanent). */
typedef struct fplane {
    const double *o;
    double n[3], na[3];
} fplane;

static void fplane_init(fplane *f, const double *o, const double *p, const double *q)
{
    double u[3], v[3];
    int k;
    for (k = 0; k < 3; k++) {
        u[k] = p[k] - o[k];
        v[k] = q[k] - o[k];
    }
    f->o = o;
    for (k = 0; k < 3; k++) {
        double x = u[(k + 1) % 3] * v[(k + 2) % 3], y = u[(k + 2) % 3] * v[(k + 1) % 3];
        f->n[k] = x - y;
        f->na[k] = fabs(x) + fabs(y);
    }
}

/* Filtered orient3d(o, p, q, d) = (d - o) · n: +1/-1 when certain, 0 when the filter
 * cannot tell (the bound of Shewchuk's first stage, with margin, on the permanent). */
static int fplane_side(const fplane *f, const double *d)
{
    double w0 = d[0] - f->o[0], w1 = d[1] - f->o[1], w2 = d[2] - f->o[2];
    double det = w0 * f->n[0] + w1 * f->n[1] + w2 * f->n[2];
    double perm = fabs(w0) * f->na[0] + fabs(w1) * f->na[1] + fabs(w2) * f->na[2];
    if (det > 1e-15 * perm)
        return 1;
    if (-det > 1e-15 * perm)
        return -1;
    return 0;
}

/* The axis of the normal's largest component (in doubles: any axis the plane is not
 * parallel to serves for projecting; this one keeps the projection fat). */
static int fplane_axis(const fplane *f)
{
    double x = fabs(f->n[0]), y = fabs(f->n[1]), z = fabs(f->n[2]);
    return x >= y && x >= z ? 0 : (y >= z ? 1 : 2);
}

/* The check's state: the result, and per result triangle its class and records. */
typedef struct chk {
    const svam_mesh *m;
    const uint32_t *posid; /* vertex -> first copy at its position */
    const csg_state *S;
    svam_ctx *ctx;
    uint8_t *cls;   /* #nt: 0 an unchanged piece of an input triangle, 2 with a rounded vertex */
    uint32_t *rec;  /* #nt×4 for unchanged ones: source << 31 | input face, its snapped
                       corners' vertex records; for rounded ones: its slot in plane */
    fplane *plane;  /* the rounded triangles' planes */
} chk;

/* orient2d(p, q, r) of points in the plane: a floating-point filter (the bound of
 * Shewchuk's first stage, with margin), the exact predicate when it cannot tell. */
static int o2(const double *p, const double *q, const double *r)
{
    double dl = (q[0] - p[0]) * (r[1] - p[1]), dr = (q[1] - p[1]) * (r[0] - p[0]), det = dl - dr;
    double bound = 4e-16 * (fabs(dl) + fabs(dr));
    if (det > bound)
        return 1;
    if (-det > bound)
        return -1;
    return svam_orient2d_sign(p, q, r);
}

/* orient2d of a, b, c projected on coordinates u, v (o2 of the projections). */
static int o2d(const double *a, const double *b, const double *c, int u, int v)
{
    double p[2], q[2], r[2];
    p[0] = a[u];
    p[1] = a[v];
    q[0] = b[u];
    q[1] = b[v];
    r[0] = c[u];
    r[1] = c[v];
    return o2(p, q, r);
}

/* Are the (closed, projected along ax) triangles a, b, with no common vertex, separated
 * by a line through an edge of one of them, the other strictly on the far side? */
static int separated_2d(const double *const a[3], const double *const b[3], int ax)
{
    double P[2][3][2];
    int pass, e, k, u = (ax + 1) % 3, v = (ax + 2) % 3;
    for (k = 0; k < 3; k++) {
        P[0][k][0] = a[k][u];
        P[0][k][1] = a[k][v];
        P[1][k][0] = b[k][u];
        P[1][k][1] = b[k][v];
    }
    for (pass = 0; pass < 2; pass++) {
        double(*x)[2] = P[pass], (*y)[2] = P[1 - pass];
        int sx = o2(x[0], x[1], x[2]);
        if (!sx)
            return 0;
        for (e = 0; e < 3; e++) {
            for (k = 0; k < 3 && o2(x[e], x[(e + 1) % 3], y[k]) == -sx; k++)
                ;
            if (k == 3)
                return 1;
        }
    }
    return 0;
}

/* Triangles a = (p, q, r) and b sharing the edge pq, s = b's third vertex: 1 when they
 * certainly meet only in pq. Either s is strictly off a's plane (then b meets that plane
 * only in pq), or, projected, r and s lie strictly on opposite sides of the line pq (the
 * plane through pq along the projection axis then holds a ∩ b, and meets each triangle
 * only in pq). Otherwise (a coplanar fold, or too close to call) the exact test decides.
 * fa: a's plane. */
static int fold_apart(const fplane *fa, const double *p, const double *q, const double *r, const double *s)
{
    int ax = fplane_axis(fa), u = (ax + 1) % 3, v = (ax + 2) % 3, sr;
    sr = o2d(p, q, r, u, v);
    if (sr && o2d(p, q, s, u, v) == -sr)
        return 1;
    return fplane_side(fa, s) != 0;
}

/* Triangles (o, a1, a2) and (o, b1, b2) sharing only the vertex o: 1 when they certainly
 * meet only in o. Either one's two other vertices are strictly on one side of the other's
 * plane (it then meets that plane only in o), or, projected along an axis, a line through
 * o and one of the four other vertices has that vertex's triangle on one side (its third
 * vertex strictly) and the other triangle's two strictly on the other. In the projection
 * with sa = orient(o, a1, a2), sb = orient(o, b1, b2), m_ij = orient(o, a_i, b_j) (exact
 * signs, antisymmetric), the four lines o-a1, o-a2, o-b1, o-b2 separate when
 * m11 = m12 = -sa, m21 = m22 = sa, m11 = m21 = sb, m12 = m22 = -sb respectively.
 * Two coplanar triangles meeting only in o always have such a line unless two of their
 * edges continue each other (then the exact test decides). fa, fb: the planes. */
static int corner_apart(const fplane *fa, const fplane *fb, const double *o, const double *a1,
                        const double *a2, const double *b1, const double *b2)
{
    int ax, u, v, sa, sb, m11, m12, m21, m22, s;
    s = fplane_side(fa, b1);
    if (s && fplane_side(fa, b2) == s)
        return 1;
    s = fplane_side(fb, a1);
    if (s && fplane_side(fb, a2) == s)
        return 1;
    ax = fplane_axis(fa);
    u = (ax + 1) % 3;
    v = (ax + 2) % 3;
    sa = o2d(o, a1, a2, u, v);
    if (!sa)
        return 0;
    m11 = o2d(o, a1, b1, u, v);
    m12 = o2d(o, a1, b2, u, v);
    if (m11 == -sa && m12 == -sa)
        return 1;
    m21 = o2d(o, a2, b1, u, v);
    m22 = o2d(o, a2, b2, u, v);
    if (m21 == sa && m22 == sa)
        return 1;
    if (!(m11 == m21 && m11) && !(m12 == m22 && m12))
        return 0;
    sb = o2d(o, b1, b2, u, v);
    return sb && ((m11 == sb && m21 == sb) || (m12 == -sb && m22 == -sb));
}

/* For triangles with no common vertex (planes fa, fb): 1 when they certainly do not
 * meet, one's plane strictly separating the other's vertices, or separated by a line in
 * the projection. */
static int apart_fast(const double *const a[3], const fplane *fa, const double *const b[3],
                      const fplane *fb)
{
    int j, k, s, side;
    for (j = 0; j < 2; j++) {
        const double *const *y = j ? a : b;
        const fplane *f = j ? fb : fa;
        side = 0;
        for (k = 0; k < 3; k++) {
            s = fplane_side(f, y[k]);
            if (!s || (side && s != side))
                break;
            side = s;
        }
        if (k == 3)
            return 1;
    }
    /* nearly coplanar: project along a's dominant normal axis */
    return separated_2d(a, b, fplane_axis(fa));
}

/* For triangles with no common vertex: 1 when y touches x's plane only in vertices (one,
 * or an edge) that lie off x, exactly. y's vertices are then on x's plane or strictly on
 * one side of it (exact signs), so x ∩ y = x ∩ conv(those on the plane): a point or a
 * segment in x's plane, separated from x by a line along an edge of either (tested in
 * the projection along an axis the plane is not parallel to). The common case: a piece
 * of one input ending on a face of the other, next to that face's triangles. fx: x's
 * plane (its filter first, the exact sign where it cannot tell). */
static int contact_apart(const double *const x[3], const fplane *fx, const double *const y[3])
{
    const double *z[3];
    double px[3][2], pz[2][2];
    int k, nz = 0, side = 0, ax, sx, e, i, j;
    for (k = 0; k < 3; k++) {
        int s = fplane_side(fx, y[k]);
        if (!s)
            s = svam_orient3d_sign(x[0], x[1], x[2], y[k]);
        if (!s)
            z[nz++] = y[k];
        else if (side && s != side)
            return 0;
        else
            side = s;
    }
    if (nz == 0 || nz == 3)
        return 0;
    ax = fplane_axis(fx);
    for (k = 0; k < 3; k++) {
        px[k][0] = x[k][(ax + 1) % 3];
        px[k][1] = x[k][(ax + 2) % 3];
    }
    for (k = 0; k < nz; k++) {
        pz[k][0] = z[k][(ax + 1) % 3];
        pz[k][1] = z[k][(ax + 2) % 3];
    }
    sx = svam_orient2d_sign(px[0], px[1], px[2]);
    if (!sx)
        return 0; /* x's plane contains the axis: the projection is not faithful */
    for (e = 0; e < 3; e++) {
        for (i = 0; i < nz; i++)
            if (svam_orient2d_sign(px[e], px[(e + 1) % 3], pz[i]) != -sx)
                break;
        if (i == nz)
            return 1;
    }
    if (nz == 2) {
        int s0 = svam_orient2d_sign(pz[0], pz[1], px[0]);
        for (j = 1; j < 3 && s0; j++)
            if (svam_orient2d_sign(pz[0], pz[1], px[j]) != s0)
                s0 = 0;
        if (s0)
            return 1;
    }
    return 0;
}

/* The index of the one bit set in a 3-bit mask, -1 when not exactly one (a triangle with
 * a repeated vertex; the exact test handles it). */
static const int bit_index[8] = {-1, 0, 1, -1, 2, -1, -1, -1};

/* svam__csg_pair_improper with the planes fa, fb of a, b (fplane_init(a[0], a[1], a[2])). */
static int pair_improper(const double *const a[3], const uint64_t ia[3], const fplane *fa,
                         const double *const b[3], const uint64_t ib[3], const fplane *fb)
{
    int ns = 0, sa = 0, sb = 0, j, k; /* sa, sb: bit k when vertex k is shared */
    for (j = 0; j < 3; j++)
        for (k = 0; k < 3; k++)
            if (ia[j] == ib[k]) {
                sa |= 1 << j;
                sb |= 1 << k;
                ns++;
            }
    if (ns == 0) {
        if (apart_fast(a, fa, b, fb) || contact_apart(a, fa, b) || contact_apart(b, fb, a))
            return 0;
    } else if (ns == 1) {
        /* the shared vertex first, keeping the cyclic order */
        int va = bit_index[sa], vb = bit_index[sb];
        if (corner_apart(fa, fb, a[va], a[(va + 1) % 3], a[(va + 2) % 3], b[(vb + 1) % 3], b[(vb + 2) % 3]))
            return 0;
    } else if (ns == 2 && bit_index[sa ^ 7] >= 0 && bit_index[sb ^ 7] >= 0) {
        int ra = bit_index[sa ^ 7], rb = bit_index[sb ^ 7]; /* the unshared vertex of each */
        if (fold_apart(fa, a[(ra + 1) % 3], a[(ra + 2) % 3], a[ra], b[rb]))
            return 0;
    }
    return svam_tri_tri_improper(a, ia, b, ib);
}

int svam__csg_pair_improper(const double *const a[3], const uint64_t ia[3], const double *const b[3],
                            const uint64_t ib[3])
{
    fplane fa, fb;
    fplane_init(&fa, a[0], a[1], a[2]);
    fplane_init(&fb, b[0], b[1], b[2]);
    return pair_improper(a, ia, &fa, b, ib, &fb);
}

/* Corner k of result triangle t: the first copy at its position. */
static const double *corner(const chk *c, uint32_t t, int k, uint64_t *id)
{
    *id = c->posid[c->m->T[3 * (size_t)t + k]];
    return c->m->V + 3 * *id;
}

/* Does the pair of result triangles i, j intersect other than in the vertices or the edge
 * they share? Exact; an error when it does. The planes of rounded triangles are kept
 * (they meet many others), the others' computed here. */
static svam_status chk_pair(const chk *c, uint32_t i, uint32_t j)
{
    const double *a[3], *b[3];
    uint64_t ia[3], ib[3];
    fplane pa, pb;
    const fplane *fa = &pa, *fb = &pb;
    int k;
    for (k = 0; k < 3; k++) {
        a[k] = corner(c, i, k, &ia[k]);
        b[k] = corner(c, j, k, &ib[k]);
    }
    if (c->cls[i] == 2)
        fa = c->plane + c->rec[4 * (size_t)i];
    else
        fplane_init(&pa, a[0], a[1], a[2]);
    if (c->cls[j] == 2)
        fb = c->plane + c->rec[4 * (size_t)j];
    else
        fplane_init(&pb, b[0], b[1], b[2]);
    if (pair_improper(a, ia, fa, b, ib, fb))
        return svam__fail(c->ctx, SVAM_E_INTERNAL,
                          "csg: rounding to doubles made result triangles %u and %u intersect",
                          (unsigned)i, (unsigned)j);
    return SVAM_OK;
}

/* Are the snapped corners of input triangle fb (mesh mb) strictly on one side of the
 * support plane of input triangle fa (mesh ma)? Exact (both inputs share one grid). */
static int plane_separates(const csg_state *S, int ma, uint32_t fa, int mb, uint32_t fb)
{
    const svam__plane *p = (const svam__plane *)S->planes.data + S->m[ma].sup[fa];
    const csg_mesh *M = &S->m[mb];
    int lt = 0, gt = 0, k;
    for (k = 0; k < 3; k++) {
        int64_t v = svam__csg_plane_at(p, M->P + 3 * M->T[3 * fb + k]);
        lt |= v <= 0;
        gt |= v >= 0;
    }
    return lt != gt;
}

/* Two unchanged triangles t, u, pieces of different input triangles (of one input or of
 * both): apart when either input triangle's plane separates the other's corners; else
 * the exact test. */
static SVAM__NOINLINE svam_status chk_unchanged_apart(const chk *c, uint32_t t, uint32_t u)
{
    const uint32_t *x = c->rec + 4 * (size_t)t, *y = c->rec + 4 * (size_t)u;
    int sx = (int)(x[0] >> 31), sy = (int)(y[0] >> 31);
    if (plane_separates(c->S, sx, x[0] & 0x7fffffffu, sy, y[0] & 0x7fffffffu) ||
        plane_separates(c->S, sy, y[0] & 0x7fffffffu, sx, x[0] & 0x7fffffffu))
        return SVAM_OK;
    return chk_pair(c, t < u ? t : u, t < u ? u : t);
}

/* Result triangles t, u with overlapping boxes: any pair with a rounded triangle by the
 * exact pair test. Two unchanged ones, pieces of input triangles: pieces of one triangle
 * are apart, and triangles of one input sharing a snapped vertex were tested exactly
 * (mark_fan_pairs in candidates.c); the others are tested here: of one input, they cross
 * only where snapping made their inputs cross and the search for that did not pair them;
 * of different inputs, the split by each other's support planes does not separate
 * pieces that only touch (an edge of A along an edge of B, a vertex of one inside the
 * other's edge, with no vertex in common: touching solids the split leaves whole). */
static svam_status chk_box_pair(void *user, uint32_t t, uint32_t u)
{
    const chk *c = (const chk *)user;
    const uint32_t *x = c->rec + 4 * (size_t)t, *y = c->rec + 4 * (size_t)u;
    int k;
    if (c->cls[t] == 2 || c->cls[u] == 2)
        return chk_pair(c, t, u);
    if (x[0] == y[0])
        return SVAM_OK;
    if (!((x[0] ^ y[0]) >> 31))
        for (k = 1; k < 4; k++)
            if (x[k] == y[1] || x[k] == y[2] || x[k] == y[3])
                return SVAM_OK;
    return chk_unchanged_apart(c, t, u);
}

/* The result's exact check. Triangles whose corners are all snapped input vertices are
 * pieces of input triangles, unchanged by rounding; every triangle with a rounded (new)
 * vertex is tested exactly for degeneracy and against every triangle near it. */
svam_status svam__csg_check_result(csg_state *S, svam_csg_result *out, const uint32_t *outv,
                                const uint32_t *posid)
{
    svam_ctx *ctx = S->ctx;
    const svam_mesh *m = &out->mesh;
    uint32_t norig = S->norig;
    size_t t, nt = m->nt, nn = 0;
    double *box;
    chk c;
    svam_status st = S->split_touching ? check_edges(ctx, m) : SVAM_OK;
    if (st)
        return st;
    c.m = m;
    c.posid = posid;
    c.S = S;
    c.ctx = ctx;
    c.plane = NULL;
    box = (double *)svam__malloc_array(ctx, nt ? nt : 1, 6 * sizeof(double));
    c.cls = (uint8_t *)svam__malloc_array(ctx, nt ? nt : 1, 1);
    c.rec = (uint32_t *)svam__malloc_array(ctx, nt ? nt : 1, 4 * sizeof(uint32_t));
    if (!box || !c.cls || !c.rec) {
        st = svam__nomem(ctx, "csg check");
        goto done;
    }
    for (t = 0; t < nt; t++) { /* class 2 here, the unchanged ones' classes below */
        const uint32_t *T = m->T + 3 * t;
        c.cls[t] = outv[T[0]] >= norig || outv[T[1]] >= norig || outv[T[2]] >= norig ? 2 : 0;
        nn += c.cls[t] == 2;
    }
    c.plane = (fplane *)svam__malloc_array(ctx, nn ? nn : 1, sizeof(fplane));
    if (!c.plane) {
        st = svam__nomem(ctx, "csg check");
        goto done;
    }
    for (t = 0, nn = 0; t < nt && !st; t++) {
        const uint32_t *T = m->T + 3 * t;
        svam__tri_box(m, t, box + 6 * t);
        if (c.cls[t] == 2) {
            uint64_t id;
            c.rec[4 * t] = (uint32_t)nn;
            fplane_init(&c.plane[nn++], corner(&c, (uint32_t)t, 0, &id), corner(&c, (uint32_t)t, 1, &id),
                        corner(&c, (uint32_t)t, 2, &id));
            if (svam__collinear3(m->V + 3 * T[0], m->V + 3 * T[1], m->V + 3 * T[2]))
                st = svam__fail(ctx, SVAM_E_INTERNAL,
                                "csg: rounding to doubles made result triangle %u degenerate", (unsigned)t);
        } else {
            uint32_t src = out->tri_source[t], f = out->tri_face[t];
            const uint32_t *vm = S->vmap + S->vbase[src], *F = S->m[src].T + 3 * (size_t)f;
            c.cls[t] = 0; /* both inputs: box_pairs then reports pairs across them too */
            c.rec[4 * t] = src << 31 | f;
            c.rec[4 * t + 1] = vm[F[0]];
            c.rec[4 * t + 2] = vm[F[1]];
            c.rec[4 * t + 3] = vm[F[2]];
        }
    }
    if (!st)
        st = svam__csg_box_pairs(ctx, box, c.cls, nt, chk_box_pair, &c);
done:
    svam__free(ctx, box);
    svam__free(ctx, c.cls);
    svam__free(ctx, c.rec);
    svam__free(ctx, c.plane);
    return st;
}
