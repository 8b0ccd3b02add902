/* geom/tritri.c — exact closed segment–segment, segment–triangle and triangle–triangle
 * intersection, and the improper-intersection test of mesh triangles that share vertices.
 * Based on: the signs of the exact orient3d / orient2d predicates only (Shewchuk 1997);
 * the signed-volume segment–triangle test (the line pq meets triangle abc iff the three
 * tetrahedra (p,q,a,b), (p,q,b,c), (p,q,c,a) do not disagree in sign); coplanar cases
 * projected along an axis the plane is not parallel to, which is an affine bijection of
 * the plane and so preserves every incidence; two closed convex sets meet iff the
 * boundary of one meets the other or one contains the other, which for triangles reduces
 * triangle–triangle to six edge–triangle tests. And the closest point of a triangle to
 * a point, in doubles (Ericson, Real-Time Collision Detection, 5.1.5). */
#include "geom/internal.h"
#include "svam/predicates.h"
#include <string.h>

static int o3(const double *a, const double *b, const double *c, const double *d)
{
    return svam_orient3d_sign(a, b, c, d);
}

/* orient2d of the projections of a, b, c dropping coordinate k. */
static int o2p(const double *a, const double *b, const double *c, int k)
{
    int u = (k + 1) % 3, v = (k + 2) % 3;
    double pa[2], pb[2], pc[2];
    pa[0] = a[u], pa[1] = a[v], pb[0] = b[u], pb[1] = b[v], pc[0] = c[u], pc[1] = c[v];
    return svam_orient2d_sign(pa, pb, pc);
}

/* An axis whose dropping projects the plane of abc one-to-one, or -1 if a, b, c are
 * collinear (then every projection is degenerate). */
static int plane_axis(const double *a, const double *b, const double *c)
{
    int k;
    for (k = 0; k < 3; k++)
        if (o2p(a, b, c, k) != 0)
            return k;
    return -1;
}

/* An axis whose dropping projects the line through p and q one-to-one (p != q). */
static int line_axis(const double *p, const double *q)
{
    int j;
    for (j = 0; j < 3; j++)
        if (p[j] != q[j])
            return (j + 1) % 3; /* keeps coordinate j, along which the line advances */
    return 0;
}

/* Closed intervals [min(a,b), max(a,b)] and [min(c,d), max(c,d)] overlap? */
static int ranges_overlap(double a, double b, double c, double d)
{
    double lo1 = a < b ? a : b, hi1 = a < b ? b : a, lo2 = c < d ? c : d, hi2 = c < d ? d : c;
    return !(hi1 < lo2 || hi2 < lo1);
}

/* Closed segments pq and rs, all four points in a plane (or on a line) that dropping k
 * projects one-to-one. */
static int seg_seg_2d(const double *p, const double *q, const double *r, const double *s, int k)
{
    int o1 = o2p(p, q, r, k), o2 = o2p(p, q, s, k), o3_ = o2p(r, s, p, k), o4 = o2p(r, s, q, k);
    int u = (k + 1) % 3, v = (k + 2) % 3;
    if (o1 * o2 > 0 || o3_ * o4 > 0)
        return 0;
    if (o1 == 0 && o2 == 0) /* all four collinear: the projected extents must overlap */
        return ranges_overlap(p[u], q[u], r[u], s[u]) && ranges_overlap(p[v], q[v], r[v], s[v]);
    return 1;
}

/* Closed segments pq and rs in space. */
static int seg_seg_3d(const double *p, const double *q, const double *r, const double *s)
{
    int k;
    if (o3(p, q, r, s) != 0)
        return 0;
    k = plane_axis(p, q, r);
    if (k < 0)
        k = plane_axis(p, q, s);
    if (k < 0)
        k = plane_axis(r, s, p);
    if (k < 0)
        k = plane_axis(r, s, q);
    if (k < 0) { /* the four points are collinear */
        if (p[0] != q[0] || p[1] != q[1] || p[2] != q[2])
            k = line_axis(p, q);
        else if (r[0] != s[0] || r[1] != s[1] || r[2] != s[2])
            k = line_axis(r, s);
        else
            k = line_axis(p, r);
    }
    return seg_seg_2d(p, q, r, s, k);
}

/* p in the closed projected triangle abc whose projected orientation s is nonzero. */
static int point_in_tri_2d(const double *p, const double *a, const double *b, const double *c,
                           int k, int s)
{
    return o2p(a, b, p, k) * s >= 0 && o2p(b, c, p, k) * s >= 0 && o2p(c, a, p, k) * s >= 0;
}

/* Segment pq in the plane of the non-degenerate triangle abc (k = plane_axis(a, b, c)). */
static int seg_tri_coplanar(const double *p, const double *q, const double *a, const double *b,
                            const double *c, int k)
{
    int s = o2p(a, b, c, k);
    return point_in_tri_2d(p, a, b, c, k, s) || point_in_tri_2d(q, a, b, c, k, s) ||
           seg_seg_2d(p, q, a, b, k) || seg_seg_2d(p, q, b, c, k) || seg_seg_2d(p, q, c, a, k);
}

int svam_segment_triangle_intersect(const double p[3], const double q[3],
                                    const double *const t[3])
{
    const double *a = t[0], *b = t[1], *c = t[2];
    int k = plane_axis(a, b, c), op, oq, s1, s2, s3;
    if (k < 0) /* a degenerate triangle is the union of its edges */
        return seg_seg_3d(p, q, a, b) || seg_seg_3d(p, q, b, c) || seg_seg_3d(p, q, c, a);
    op = o3(a, b, c, p);
    oq = o3(a, b, c, q);
    if (op * oq > 0)
        return 0;
    if (op == 0 && oq == 0)
        return seg_tri_coplanar(p, q, a, b, c, k);
    /* pq crosses (or touches) the plane at one point: inside iff no strict disagreement */
    s1 = o3(p, q, a, b);
    s2 = o3(p, q, b, c);
    s3 = o3(p, q, c, a);
    return !((s1 > 0 || s2 > 0 || s3 > 0) && (s1 < 0 || s2 < 0 || s3 < 0));
}

/* All three vertices of b strictly on one side of the plane of a (a non-degenerate)? */
static int separated_by_plane(const double *const a[3], const double *const b[3])
{
    int s0 = o3(a[0], a[1], a[2], b[0]), s1, s2;
    if (s0 == 0)
        return 0;
    s1 = o3(a[0], a[1], a[2], b[1]);
    s2 = o3(a[0], a[1], a[2], b[2]);
    return s0 == s1 && s0 == s2;
}

int svam_tri_tri_intersect(const double *const a[3], const double *const b[3])
{
    int i;
    if (separated_by_plane(a, b) || separated_by_plane(b, a))
        return 0;
    for (i = 0; i < 3; i++)
        if (svam_segment_triangle_intersect(a[i], a[(i + 1) % 3], b) ||
            svam_segment_triangle_intersect(b[i], b[(i + 1) % 3], a))
            return 1;
    return 0;
}

static int same_point(const double *p, const double *q)
{
    return p[0] == q[0] && p[1] == q[1] && p[2] == q[2];
}

/* Triangles (u, w, x) and (u, w, y) sharing the edge uw: do they meet off segment uw? */
static int improper_edge(const double *u, const double *w, const double *x, const double *y)
{
    int k, j, sx, sy;
    double tu, tw, tx, ty, lo, hi;
    if (same_point(u, w)) /* two distinct vertices at one point of both triangles */
        return 1;
    if (o3(u, w, x, y) != 0) /* distinct planes through the line uw */
        return 0;
    k = plane_axis(u, w, x);
    if (k < 0)
        k = plane_axis(u, w, y);
    if (k >= 0) { /* x or y off the line: improper iff both strictly on the same side */
        sx = o2p(u, w, x, k);
        sy = o2p(u, w, y, k);
        return sx * sy > 0;
    }
    /* everything on the line uw: compare the two segments along a coordinate it
     * advances in */
    j = (line_axis(u, w) + 2) % 3;
    tu = u[j], tw = w[j], tx = x[j], ty = y[j];
    lo = tu < tw ? tu : tw;
    hi = tu < tw ? tw : tu;
    /* A = hull(u, w, x) ⊇ [lo, hi]: A ∩ B leaves [lo, hi] iff x and y stick out at the
     * same end */
    return (tx < lo && ty < lo) || (tx > hi && ty > hi);
}

int svam_tri_tri_improper(const double *const a[3], const uint64_t ia[3],
                          const double *const b[3], const uint64_t ib[3])
{
    int i, j, shared = 0, sa[3] = {-1, -1, -1}, sb[3] = {-1, -1, -1};
    if (ia[0] == ia[1] || ia[1] == ia[2] || ia[0] == ia[2] || ib[0] == ib[1] ||
        ib[1] == ib[2] || ib[0] == ib[2])
        return svam_tri_tri_intersect(a, b) != 0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (ia[i] == ib[j]) {
                sa[i] = j;
                sb[j] = i;
                shared++;
            }
    if (shared == 0)
        return svam_tri_tri_intersect(a, b) != 0;
    if (shared == 3)
        return 1;
    if (shared == 1) {
        /* A ∩ B is convex and contains v; any other common point w puts the far end of
         * the ray v→w inside A (on A's edge opposite v) or inside B (on B's). */
        i = sa[0] >= 0 ? 0 : sa[1] >= 0 ? 1 : 2;
        j = sa[i];
        return svam_segment_triangle_intersect(a[(i + 1) % 3], a[(i + 2) % 3], b) ||
               svam_segment_triangle_intersect(b[(j + 1) % 3], b[(j + 2) % 3], a);
    }
    i = sa[0] < 0 ? 0 : sa[1] < 0 ? 1 : 2; /* a's vertex not shared */
    j = sb[0] < 0 ? 0 : sb[1] < 0 ? 1 : 2;
    return improper_edge(a[(i + 1) % 3], a[(i + 2) % 3], a[i], b[j]);
}

/* Closest point of triangle (a, b, c) to p, by the region of the triangle's plane p
 * projects into (vertex, edge or face region). */
void svam__closest_on_triangle(const double *p, const double *a, const double *b,
                               const double *c, double *q)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, v, w, den;
    int k;
    for (k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k];
        bp[k] = p[k] - b[k], cp[k] = p[k] - c[k];
    }
#define DOT3(u, w) ((u)[0] * (w)[0] + (u)[1] * (w)[1] + (u)[2] * (w)[2])
    d1 = DOT3(ab, ap), d2 = DOT3(ac, ap);
    d3 = DOT3(ab, bp), d4 = DOT3(ac, bp);
    d5 = DOT3(ab, cp), d6 = DOT3(ac, cp);
#undef DOT3
    if (d1 <= 0 && d2 <= 0) { /* vertex a */
        memcpy(q, a, 3 * sizeof *q);
        return;
    }
    if (d3 >= 0 && d4 <= d3) { /* vertex b */
        memcpy(q, b, 3 * sizeof *q);
        return;
    }
    if (d6 >= 0 && d5 <= d6) { /* vertex c */
        memcpy(q, c, 3 * sizeof *q);
        return;
    }
    vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) { /* edge ab */
        v = d1 / (d1 - d3);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + v * ab[k];
        return;
    }
    vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) { /* edge ac */
        w = d2 / (d2 - d6);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + w * ac[k];
        return;
    }
    va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) { /* edge bc */
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (k = 0; k < 3; k++)
            q[k] = b[k] + w * (c[k] - b[k]);
        return;
    }
    den = va + vb + vc;
    if (!(den > 0)) { /* degenerate triangle: its first vertex */
        memcpy(q, a, 3 * sizeof *q);
        return;
    }
    v = vb / den, w = vc / den;
    for (k = 0; k < 3; k++)
        q[k] = a[k] + v * ab[k] + w * ac[k];
}
