/* geom/repair_degenerate.c — zero-area triangles (three distinct corners collinear,
 * exactly or up to rounding) and folded pairs removed without opening the surface: the
 * longest edge is flipped with the neighbour across it (the two new triangles tile the
 * neighbour), or where that is not allowed the shortest edge is collapsed under the link
 * condition. A fold (a triangle lying back on its neighbour across their shared edge, the
 * apex inside the neighbour) is undone by flipping that edge.
 * Why "up to rounding": TetGen 1.5 tests collinearity and coplanarity with a relative
 * tolerance (1e-8), so a cap whose apex is 1e-15 of its base off the base line, which the
 * exact test calls a triangle, is a degenerate facet to it and crashes its constrained
 * Delaunay step (measured on the corpus' DIP8, SOIC8 and TFBGA64 models), as does a
 * hole fill folded flat onto its neighbour (the HC49 crystal).
 * Based on: edge flips and collapses of mesh optimisation (Hoppe et al. 1993), the link
 * condition of Dey, Edelsbrunner et al. ("Topology preserving edge contraction", 1999);
 * needle and cap removal as in Botsch & Kobbelt, "A robust procedure to eliminate
 * degenerate faces from triangle meshes" (2001). */
#include "internal.h"
#include <math.h>

/* A triangle whose smallest height is at most this fraction of its longest edge counts
 * as zero-area: TetGen's relative tolerance (-T, 1e-8). Removing it moves the surface by
 * that height at most. */
#define NEAR_ZERO_REL 1e-8
/* A pair of adjacent triangles is folded when the apex of one lies within this fraction
 * of the other's longest edge of the other's plane, on its inner side of the shared edge
 * (inside it in projection), the two normals pointing opposite ways. */
#define FOLD_REL 1e-8

typedef svam__rmesh work;

typedef struct zstate {
    work *w;
    double tol;                /* absolute flatness tolerance (0: the relative one only) */
    svam__topo tp;
    uint32_t *vt_off, *vt;     /* welded vertex -> triangles (CSR, #nu+1 and #3nt) */
    unsigned char *ttouch;     /* #nt: changed in this pass */
    unsigned char *vtouch;     /* #nu: a vertex of a change in this pass */
} zstate;

static const double *P(const work *w, uint32_t i) { return w->V + 3 * (size_t)i; }

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static double dist2(const double *a, const double *b)
{
    double d[3];
    d[0] = a[0] - b[0], d[1] = a[1] - b[1], d[2] = a[2] - b[2];
    return dot3(d, d);
}

/* a, b, c collinear exactly, or up to NEAR_ZERO_REL (twice the area <= REL × L², L the
 * longest edge: the smallest height is at most REL × L) or to the absolute tol (the
 * smallest height is at most tol) */
static int flat3(const double *a, const double *b, const double *c, double tol)
{
    double n[3], l2 = dist2(a, b), m;
    if (svam__collinear3(a, b, c))
        return 1;
    m = dist2(b, c), l2 = m > l2 ? m : l2;
    m = dist2(c, a), l2 = m > l2 ? m : l2;
    svam__tri_cross(a, b, c, n);
    return sqrt(dot3(n, n)) <= (NEAR_ZERO_REL * sqrt(l2) > tol ? NEAR_ZERO_REL * sqrt(l2) : tol) *
                                   sqrt(l2);
}

static int zero_area(const work *w, size_t t, double tol)
{
    const uint32_t *f = w->T + 3 * t;
    return flat3(P(w, f[0]), P(w, f[1]), P(w, f[2]), tol);
}

/* corner of t holding the point between the other two (the median along the axis of
 * largest extent, on which collinear distinct points are distinct; for a near-collinear
 * one the corner whose projection falls inside the opposite edge) */
static int middle_corner(const work *w, size_t t)
{
    const uint32_t *f = w->T + 3 * t;
    double ext[3];
    int k, ax = 0, c;
    for (k = 0; k < 3; k++) {
        double lo = P(w, f[0])[k], hi = lo;
        for (c = 1; c < 3; c++) {
            double x = P(w, f[c])[k];
            lo = x < lo ? x : lo;
            hi = x > hi ? x : hi;
        }
        ext[k] = hi - lo;
    }
    ax = ext[1] > ext[ax] ? 1 : ax;
    ax = ext[2] > ext[ax] ? 2 : ax;
    for (c = 0; c < 3; c++) {
        double x = P(w, f[c])[ax], y = P(w, f[(c + 1) % 3])[ax], z = P(w, f[(c + 2) % 3])[ax];
        if ((y < x && x < z) || (z < x && x < y))
            return c;
    }
    return -1; /* two corners coincide: not for this step */
}

/* edge index of welded pair (u, v) in tp, or SVAM_NONE */
static uint32_t find_edge(const svam__topo *tp, uint32_t u, uint32_t v)
{
    uint32_t lo = 0, hi = (uint32_t)tp->ne, a = u < v ? u : v, b = u < v ? v : u;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2, h = tp->he[tp->edge[mid]];
        uint32_t x = SVAM__HE_FROM(tp, h), y = SVAM__HE_TO(tp, h);
        uint32_t p = x < y ? x : y, q = x < y ? y : x;
        if (p < a || (p == a && q < b))
            lo = mid + 1;
        else
            hi = mid;
    }
    if (lo < tp->ne) {
        uint32_t h = tp->he[tp->edge[lo]], x = SVAM__HE_FROM(tp, h), y = SVAM__HE_TO(tp, h);
        if ((x == a && y == b) || (x == b && y == a))
            return lo;
    }
    return SVAM_NONE;
}

/* |b - a| < |b - c| for welded vertices (positions of their representatives) */
static int dist2_lt(const work *w, const svam__topo *tp, uint32_t b, uint32_t a, uint32_t c)
{
    const double *pb = P(w, tp->rep[b]), *pa = P(w, tp->rep[a]), *pc = P(w, tp->rep[c]);
    double da = 0, dc = 0;
    int k;
    for (k = 0; k < 3; k++) {
        da += (pb[k] - pa[k]) * (pb[k] - pa[k]);
        dc += (pb[k] - pc[k]) * (pb[k] - pc[k]);
    }
    return da < dc;
}

static int same_point(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Flip the edge c -> a of t = (a, b, c) (b its corner mid) with the neighbour (a, c, d):
 * (a, b, d), (b, c, d). For a sliver (b between a and c) the new triangles tile the
 * neighbour; for a fold (d over t) they tile t minus the neighbour. Both must be proper
 * triangles facing the way ref (the neighbour's normal for a sliver, t's for a fold)
 * does. 1 when done, -1 when it waits for the next pass (a triangle or vertex changed in
 * this one), 0 when it is not allowed. */
static int try_flip(zstate *Z, uint32_t t, int mid, int fold)
{
    work *w = Z->w;
    const svam__topo *tp = &Z->tp;
    uint32_t b = w->T[3 * t + mid], c = w->T[3 * t + (mid + 1) % 3], a = w->T[3 * t + (mid + 2) % 3];
    uint32_t h = 3 * t + (uint32_t)(mid + 1) % 3, e = find_edge(tp, tp->vid[c], tp->vid[a]);
    uint32_t h2, t2, d;
    double ref[3], n[3];
    if (e == SVAM_NONE || tp->edge[e + 1] - tp->edge[e] != 2)
        return 0;
    h2 = tp->he[tp->edge[e]] == h ? tp->he[tp->edge[e] + 1] : tp->he[tp->edge[e]];
    t2 = h2 / 3;
    if (t2 == t || tp->vid[w->T[h2]] != tp->vid[a])
        return 0; /* the neighbour must run a -> c: consistently oriented */
    if (Z->ttouch[t2])
        return -1;
    d = w->T[3 * t2 + (h2 % 3 + 2) % 3];
    if (Z->vtouch[tp->vid[d]] || Z->vtouch[tp->vid[a]] || Z->vtouch[tp->vid[b]] ||
        Z->vtouch[tp->vid[c]])
        return -1;
    if (tp->vid[d] == tp->vid[b] || find_edge(tp, tp->vid[b], tp->vid[d]) != SVAM_NONE)
        return 0;
    if (flat3(P(w, a), P(w, b), P(w, d), Z->tol) || flat3(P(w, b), P(w, c), P(w, d), Z->tol))
        return 0;
    if (fold)
        svam__tri_cross(P(w, a), P(w, b), P(w, c), ref);
    else
        svam__tri_cross(P(w, a), P(w, c), P(w, d), ref);
    svam__tri_cross(P(w, a), P(w, b), P(w, d), n);
    if (!(dot3(n, ref) > 0))
        return 0;
    svam__tri_cross(P(w, b), P(w, c), P(w, d), n);
    if (!(dot3(n, ref) > 0))
        return 0;
    w->T[3 * t] = a;
    w->T[3 * t + 1] = b;
    w->T[3 * t + 2] = d;
    w->T[3 * t2] = b;
    w->T[3 * t2 + 1] = c;
    w->T[3 * t2 + 2] = d;
    Z->ttouch[t] = Z->ttouch[t2] = 1;
    Z->vtouch[tp->vid[a]] = Z->vtouch[tp->vid[b]] = Z->vtouch[tp->vid[c]] = Z->vtouch[tp->vid[d]] = 1;
    return 1;
}

/* The corner of t opposite an edge along which t's neighbour is folded back onto t (its
 * apex d within FOLD_REL of t's plane and strictly inside t in projection, its normal
 * opposite t's), or -1. */
static int fold_corner(const zstate *Z, uint32_t t)
{
    const work *w = Z->w;
    const svam__topo *tp = &Z->tp;
    const uint32_t *f = w->T + 3 * (size_t)t;
    double n[3], l2 = 0, nn;
    int k;
    svam__tri_cross(P(w, f[0]), P(w, f[1]), P(w, f[2]), n);
    nn = dot3(n, n);
    for (k = 0; k < 3; k++) {
        double m = dist2(P(w, f[k]), P(w, f[(k + 1) % 3]));
        l2 = m > l2 ? m : l2;
    }
    if (!(nn > 0))
        return -1;
    for (k = 0; k < 3; k++) {
        uint32_t a = f[(k + 2) % 3], c = f[(k + 1) % 3], h = 3 * t + (uint32_t)(k + 1) % 3, h2;
        uint32_t e = find_edge(tp, tp->vid[c], tp->vid[a]);
        const double *pd;
        double n2[3], u[3], dist;
        int i, inside = 1;
        if (e == SVAM_NONE || tp->edge[e + 1] - tp->edge[e] != 2)
            continue;
        h2 = tp->he[tp->edge[e]] == h ? tp->he[tp->edge[e] + 1] : tp->he[tp->edge[e]];
        if (h2 / 3 == t || tp->cdeg[h2 / 3])
            continue;
        pd = P(w, w->T[3 * (h2 / 3) + (h2 % 3 + 2) % 3]);
        svam__tri_cross(P(w, w->T[3 * (h2 / 3)]), P(w, w->T[3 * (h2 / 3) + 1]),
                        P(w, w->T[3 * (h2 / 3) + 2]), n2);
        if (!(dot3(n, n2) < 0))
            continue;
        for (i = 0; i < 3; i++)
            u[i] = pd[i] - P(w, f[0])[i];
        dist = fabs(dot3(u, n)) / sqrt(nn);
        if (!(dist <= FOLD_REL * sqrt(l2) || dist <= Z->tol))
            continue;
        /* inside: d on the inner side of each edge of t (sub-triangle normals along n) */
        for (i = 0; i < 3 && inside; i++) {
            double m[3];
            svam__tri_cross(P(w, f[i]), P(w, f[(i + 1) % 3]), pd, m);
            inside = dot3(m, n) > 0;
        }
        if (inside)
            return k;
    }
    return -1;
}

/* is welded vertex x a corner of triangle s? */
static int has_vertex(const zstate *Z, uint32_t s, uint32_t x)
{
    const uint32_t *f = Z->w->T + 3 * (size_t)s;
    return Z->tp.vid[f[0]] == x || Z->tp.vid[f[1]] == x || Z->tp.vid[f[2]] == x;
}

/* Collapse welded vertex b into x along edge b-x of sliver t: edge b-x manifold, the link
 * condition (the vertices adjacent to both are the two opposite the edge), and every
 * triangle around b that survives stays non-degenerate and keeps the side its normal
 * faces. 1 when done. */
static int try_collapse(zstate *Z, uint32_t t, uint32_t b, uint32_t x)
{
    work *w = Z->w;
    const svam__topo *tp = &Z->tp;
    uint32_t e = find_edge(tp, b, x), i, j, xi = tp->rep[x], common = 0;
    if (e == SVAM_NONE || tp->edge[e + 1] - tp->edge[e] != 2 || Z->vtouch[b] || Z->vtouch[x])
        return 0;
    (void)t;
    /* link condition: count vertices adjacent to both b and x */
    for (i = Z->vt_off[b]; i < Z->vt_off[b + 1]; i++) {
        uint32_t s = Z->vt[i];
        const uint32_t *f = w->T + 3 * (size_t)s;
        int k;
        if (Z->ttouch[s])
            return 0;
        for (k = 0; k < 3; k++) {
            uint32_t y = tp->vid[f[k]];
            int seen = 0;
            if (y == b || y == x)
                continue;
            for (j = Z->vt_off[b]; j < i && !seen; j++)
                seen = has_vertex(Z, Z->vt[j], y);
            for (j = Z->vt_off[x]; j < Z->vt_off[x + 1] && !seen; j++)
                if (has_vertex(Z, Z->vt[j], y)) {
                    common++;
                    seen = 1;
                }
        }
    }
    if (common != 2)
        return 0;
    for (i = Z->vt_off[b]; i < Z->vt_off[b + 1]; i++) {
        uint32_t s = Z->vt[i];
        const uint32_t *f = w->T + 3 * (size_t)s;
        const double *q[3];
        double n0[3], n1[3];
        int k;
        if (has_vertex(Z, s, x))
            continue; /* becomes a repeated-vertex triangle, dropped */
        for (k = 0; k < 3; k++)
            q[k] = tp->vid[f[k]] == b ? P(w, xi) : P(w, f[k]);
        if (flat3(q[0], q[1], q[2], Z->tol))
            return 0;
        if (!flat3(P(w, f[0]), P(w, f[1]), P(w, f[2]), Z->tol)) {
            svam__tri_cross(P(w, f[0]), P(w, f[1]), P(w, f[2]), n0);
            svam__tri_cross(q[0], q[1], q[2], n1);
            if (!(n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] > 0))
                return 0;
        }
    }
    for (i = Z->vt_off[b]; i < Z->vt_off[b + 1]; i++) {
        uint32_t s = Z->vt[i], *f = w->T + 3 * (size_t)s;
        int k;
        for (k = 0; k < 3; k++) {
            if (tp->vid[f[k]] != b && tp->vid[f[k]] != x)
                Z->vtouch[tp->vid[f[k]]] = 1;
            if (tp->vid[f[k]] == b)
                f[k] = xi;
        }
        Z->ttouch[s] = 1;
    }
    Z->vtouch[b] = Z->vtouch[x] = 1;
    return 1;
}

static svam_status vertex_triangles(svam_ctx *ctx, zstate *Z)
{
    const svam__topo *tp = &Z->tp;
    size_t t, i;
    int k;
    Z->vt_off = (uint32_t *)svam__calloc(ctx, tp->nu + 1, sizeof *Z->vt_off);
    Z->vt = (uint32_t *)svam__malloc_array(ctx, 3 * tp->nt + 1, sizeof *Z->vt);
    if (!Z->vt_off || !Z->vt)
        return svam__nomem(ctx, "degenerate repair");
    for (t = 0; t < tp->nt; t++)
        for (k = 0; k < 3; k++)
            if (!tp->cdeg[t])
                Z->vt_off[tp->tw[3 * t + k] + 1]++;
    for (i = 0; i < tp->nu; i++)
        Z->vt_off[i + 1] += Z->vt_off[i];
    for (t = 0; t < tp->nt; t++)
        for (k = 0; k < 3; k++)
            if (!tp->cdeg[t])
                Z->vt[Z->vt_off[tp->tw[3 * t + k]]++] = (uint32_t)t;
    /* the fill moved each offset to the end of its range; shift back */
    for (i = tp->nu; i > 0; i--)
        Z->vt_off[i] = Z->vt_off[i - 1];
    Z->vt_off[0] = 0;
    return SVAM_OK;
}

/* one pass over the zero-area triangles; *changed when something was done */
static svam_status zero_pass(svam_ctx *ctx, work *w, double tol, svam_repair_report *rep,
                             int *changed, size_t *left)
{
    svam_mesh m = svam__rmesh_view(w);
    zstate Z;
    unsigned char *drop = NULL;
    size_t t, ndrop = 0;
    svam_status st;
    memset(&Z, 0, sizeof Z);
    Z.w = w;
    Z.tol = tol;
    *changed = 0;
    *left = 0;
    st = svam__topo_build(ctx, &m, &Z.tp);
    if (st)
        return st;
    st = vertex_triangles(ctx, &Z);
    Z.ttouch = (unsigned char *)svam__calloc(ctx, w->nt + 1, 1);
    Z.vtouch = (unsigned char *)svam__calloc(ctx, Z.tp.nu + 1, 1);
    if (!st && (!Z.ttouch || !Z.vtouch))
        st = svam__nomem(ctx, "degenerate repair");
    for (t = 0; !st && t < w->nt; t++) {
        int mid, flip;
        uint32_t b, a, c;
        if (Z.ttouch[t] || Z.tp.cdeg[t])
            continue;
        if (!zero_area(w, t, tol)) {
            /* a fold: counted with the flipped slivers (a fold is a zero-volume wedge) */
            if ((mid = fold_corner(&Z, (uint32_t)t)) >= 0 &&
                (flip = try_flip(&Z, (uint32_t)t, mid, 1)) != 0) {
                rep->degenerate_flipped += flip > 0;
                *changed = 1;
            }
            continue;
        }
        if ((mid = middle_corner(w, t)) < 0)
            continue;
        flip = try_flip(&Z, (uint32_t)t, mid, 0);
        if (flip) {
            rep->degenerate_flipped += flip > 0;
            *changed = 1; /* done, or another pass will try again */
            (*left) += flip < 0;
            continue;
        }
        b = Z.tp.vid[w->T[3 * t + mid]];
        c = Z.tp.vid[w->T[3 * t + (mid + 1) % 3]];
        a = Z.tp.vid[w->T[3 * t + (mid + 2) % 3]];
        if (dist2_lt(w, &Z.tp, b, a, c) ? try_collapse(&Z, (uint32_t)t, b, a) || try_collapse(&Z, (uint32_t)t, b, c)
                                 : try_collapse(&Z, (uint32_t)t, b, c) || try_collapse(&Z, (uint32_t)t, b, a)) {
            rep->degenerate_collapsed++;
            *changed = 1;
            ndrop += 2;
            continue;
        }
        (*left)++;
    }
    if (!st && ndrop) {
        drop = (unsigned char *)svam__calloc(ctx, w->nt + 1, 1);
        if (!drop)
            st = svam__nomem(ctx, "degenerate repair");
        for (t = 0; !st && t < w->nt; t++) {
            const uint32_t *f = w->T + 3 * t;
            drop[t] = (unsigned char)(same_point(P(w, f[0]), P(w, f[1])) ||
                                      same_point(P(w, f[1]), P(w, f[2])) ||
                                      same_point(P(w, f[2]), P(w, f[0])));
        }
        if (!st)
            svam__rmesh_drop(w, drop);
    }
    svam__free(ctx, drop);
    svam__free(ctx, Z.vt_off);
    svam__free(ctx, Z.vt);
    svam__free(ctx, Z.ttouch);
    svam__free(ctx, Z.vtouch);
    svam__topo_free(ctx, &Z.tp);
    return st;
}

/* A zero-area triangle left over whose every edge is used once or more than twice bounds
 * nothing: deleting it closes edges (1 -> 0 uses) or makes them manifold (3 -> 2). One
 * with an edge used exactly twice stays (deleting it would open that edge). */
static svam_status drop_dangling(svam_ctx *ctx, work *w, double tol, svam_repair_report *rep)
{
    svam_mesh m = svam__rmesh_view(w);
    svam__topo tp;
    unsigned char *drop;
    size_t t, n = 0;
    svam_status st = svam__topo_build(ctx, &m, &tp);
    if (st)
        return st;
    drop = (unsigned char *)svam__calloc(ctx, w->nt + 1, 1);
    if (!drop) {
        svam__topo_free(ctx, &tp);
        return svam__nomem(ctx, "degenerate repair");
    }
    for (t = 0; t < w->nt; t++) {
        int k, keep = 0;
        if (tp.cdeg[t] || !zero_area(w, t, tol))
            continue;
        for (k = 0; k < 3 && !keep; k++) {
            uint32_t e = find_edge(&tp, tp.tw[3 * t + k], tp.tw[3 * t + (k + 1) % 3]);
            keep = e == SVAM_NONE || tp.edge[e + 1] - tp.edge[e] == 2;
        }
        drop[t] = (unsigned char)!keep;
        n += drop[t];
    }
    if (n) {
        svam__rmesh_drop(w, drop);
        rep->degenerate_removed += n;
        rep->degenerate_left -= n < rep->degenerate_left ? n : rep->degenerate_left;
    }
    svam__free(ctx, drop);
    svam__topo_free(ctx, &tp);
    return SVAM_OK;
}

svam_status svam__repair_zero_area(svam_ctx *ctx, svam__rmesh *w, double tol,
                                   svam_repair_report *rep)
{
    int pass, changed = 1;
    size_t left = 0;
    svam_status st = SVAM_OK;
    /* a pass leaves the neighbours of each change for the next: chains of slivers need as
       many passes as they are long, capped */
    for (pass = 0; pass < 64 && changed && st == SVAM_OK; pass++)
        st = zero_pass(ctx, w, tol, rep, &changed, &left);
    if (st == SVAM_OK)
        rep->degenerate_left = left;
    if (st == SVAM_OK && left)
        st = drop_dangling(ctx, w, tol, rep);
    return st;
}
