/* geom/predicates.c — adaptive exact orient2d, orient3d, incircle, insphere and the
 * lifted symbolic perturbation of insphere.
 * Based on: J. R. Shewchuk, "Adaptive precision floating-point arithmetic and fast robust
 * geometric predicates", Discrete Comput. Geom. 18 (1997): error-free transformations
 * (Knuth two-sum, Dekker fast-two-sum, Veltkamp split / Dekker product), expansion
 * arithmetic with zero elimination, and the forward error bounds of the floating-point
 * filters (stages A and B); O. Devillers & M. Teillaud, "Perturbations for Delaunay and
 * weighted Delaunay 3D triangulations", CGTA 44 (2011) and B. Lévy, "Robustness and
 * efficiency of geometric programs: the Predicate Construction Kit", CAD 72 (2016): the
 * perturbation of the lifted coordinate, decided by the cofactors of the lifted
 * determinant (Edelsbrunner & Mücke's Simulation of Simplicity, 1990, applied to one
 * column).
 *
 * Evaluation: stage A is the plain floating-point determinant with a static error bound;
 * stage B evaluates the determinant of the ROUNDED differences exactly as an expansion,
 * which is the exact answer whenever every difference was exact (the common degenerate
 * case: grid points, points of a float mesh) and is otherwise accepted under Shewchuk's
 * stage-B bound; everything else goes to the exact lifted determinant of the raw
 * coordinates. Shewchuk's stage C is left out: it only speeds up inputs that are nearly,
 * but not exactly, degenerate with inexact differences, and cannot decide exact zeros.
 * Between stages A and B, points that share coordinates exactly (faces parallel to a
 * coordinate plane, surfaces swept along an axis: the exact zeros of sampled CAD
 * surfaces) are decided by exact factorisations into a coordinate difference and a 2D
 * predicate, or recognised as the corners of an axis rectangle (see "Exact reductions").
 * For callers that can convert a whole point set to integers at one power-of-two scale
 * (the Delaunay code), orient3d and the perturbed insphere are also evaluated exactly in
 * fixed-width integer arithmetic (fixed.c).
 *
 * Internally orient3d and insphere are computed with Shewchuk's signs (det[a−d; b−d; c−d]
 * and det[a−e, |a−e|²; ...]); the public functions negate them (see predicates.h). */
#include "svam/predicates.h"
#include "geom/predicates_internal.h"
#include <float.h>
#include <math.h>

/* Half an ulp of 1 (2^-53) and the Veltkamp splitter 2^27 + 1. */
#define EPS (DBL_EPSILON * 0.5)
#define SPLITTER 134217729.0

/* Shewchuk's error-bound coefficients for the evaluation orders used below. */
#define CCW_A ((3.0 + 16.0 * EPS) * EPS)
#define CCW_B ((2.0 + 12.0 * EPS) * EPS)
#define O3D_A ((7.0 + 56.0 * EPS) * EPS)
#define O3D_B ((3.0 + 28.0 * EPS) * EPS)
#define ICC_A ((10.0 + 96.0 * EPS) * EPS)
#define ICC_B ((4.0 + 48.0 * EPS) * EPS)
#define ISP_A ((16.0 + 224.0 * EPS) * EPS)
#define ISP_B ((5.0 + 72.0 * EPS) * EPS)

/* ---- Error-free transformations --------------------------------------------------------
 * Each writes x = fl(op) and y with x + y equal to the exact result. They rely on
 * round-to-nearest double arithmetic with no contraction (the build passes
 * -ffp-contract=off; tests/geom checks it). */

static void two_sum(double a, double b, double *x, double *y)
{
    double s = a + b, bv = s - a, av = s - bv;
    *x = s;
    *y = (a - av) + (b - bv);
}

/* Requires |a| >= |b| (or a == 0). */
static void fast_two_sum(double a, double b, double *x, double *y)
{
    double s = a + b;
    *x = s;
    *y = b - (s - a);
}

/* The rounding error of d = fl(a - b). */
static double two_diff_tail(double a, double b, double d)
{
    double bv = a - d, av = d + bv;
    return (a - av) + (bv - b);
}

/* a = hi + lo with hi and lo of at most 26 significant bits each. */
static void split(double a, double *hi, double *lo)
{
    double c = SPLITTER * a, big = c - a;
    *hi = c - big;
    *lo = a - *hi;
}

static void two_product_presplit(double a, double b, double bhi, double blo, double *x,
                                 double *y)
{
    double p = a * b, ahi, alo, err1, err2, err3;
    split(a, &ahi, &alo);
    *x = p;
    err1 = p - ahi * bhi;
    err2 = err1 - alo * bhi;
    err3 = err2 - ahi * blo;
    *y = alo * blo - err3;
}

static void two_product(double a, double b, double *x, double *y)
{
    double bhi, blo;
    split(b, &bhi, &blo);
    two_product_presplit(a, b, bhi, blo, x, y);
}

void svam__veltkamp_split(double a, double *hi, double *lo) { split(a, hi, lo); }

void svam__two_product(double a, double b, double *x, double *y) { two_product(a, b, x, y); }

/* ---- Expansions ------------------------------------------------------------------------
 * An expansion is an array of nonoverlapping doubles in increasing magnitude whose exact
 * sum is the value; zero components are eliminated except that 0 is stored as {0}.
 * Every routine returns the new length and never reads past the given lengths. */

/* h = a * b exactly (length 1 or 2). */
static int prod_exp(double a, double b, double *h)
{
    double x, y;
    two_product(a, b, &x, &y);
    if (y != 0.0) {
        h[0] = y;
        h[1] = x;
        return 2;
    }
    h[0] = x;
    return 1;
}

/* The component of e or f with the smaller magnitude, advancing its index. */
static double take_smaller(const double *e, int elen, int *i, const double *f, int flen, int *j)
{
    if (*j >= flen || (*i < elen && fabs(e[*i]) <= fabs(f[*j])))
        return e[(*i)++];
    return f[(*j)++];
}

/* h = e + f (Shewchuk's fast expansion sum: merge by magnitude, then a chain of
 * two-sums). h holds up to elen + flen components and may not alias e or f. */
static int exp_sum(int elen, const double *e, int flen, const double *f, double *h)
{
    int i = 0, j = 0, n, k = 0;
    double q = take_smaller(e, elen, &i, f, flen, &j), qn, hh;
    for (n = 1; n < elen + flen; n++) {
        two_sum(q, take_smaller(e, elen, &i, f, flen, &j), &qn, &hh);
        q = qn;
        if (hh != 0.0)
            h[k++] = hh;
    }
    if (q != 0.0 || k == 0)
        h[k++] = q;
    return k;
}

/* h = b * e (up to 2·elen components; may not alias e). */
static int exp_scale(int elen, const double *e, double b, double *h)
{
    double bhi, blo, q, p1, p0, sum, hh;
    int i, k = 0;
    split(b, &bhi, &blo);
    two_product_presplit(e[0], b, bhi, blo, &q, &hh);
    if (hh != 0.0)
        h[k++] = hh;
    for (i = 1; i < elen; i++) {
        two_product_presplit(e[i], b, bhi, blo, &p1, &p0);
        two_sum(q, p0, &sum, &hh);
        if (hh != 0.0)
            h[k++] = hh;
        fast_two_sum(p1, sum, &q, &hh);
        if (hh != 0.0)
            h[k++] = hh;
    }
    if (q != 0.0 || k == 0)
        h[k++] = q;
    return k;
}

/* Renormalise e in place to an equal expansion with no two adjacent components (usually
 * far shorter), so that the products that follow stay small (Shewchuk's Compress). */
static int exp_compress(int elen, double *e)
{
    int i, bottom = elen - 1, top = 0;
    double q = e[bottom], qn, lo;
    for (i = elen - 2; i >= 0; i--) { /* from the top: gather into few large components */
        fast_two_sum(q, e[i], &qn, &lo);
        if (lo != 0.0) {
            e[bottom--] = qn;
            q = lo;
        } else {
            q = qn;
        }
    }
    for (i = bottom + 1; i < elen; i++) { /* from the bottom: carry the small parts up */
        fast_two_sum(e[i], q, &qn, &lo);
        if (lo != 0.0)
            e[top++] = lo;
        q = qn;
    }
    e[top] = q;
    return top + 1;
}

static void exp_negate(int elen, double *e)
{
    int i;
    for (i = 0; i < elen; i++)
        e[i] = -e[i];
}

/* An approximation of the value whose sign is exactly the expansion's sign (the sign of
 * its largest component). */
static double exp_value(int elen, const double *e)
{
    double s = 0.0, top = e[elen - 1];
    int i;
    for (i = 0; i < elen; i++)
        s += e[i];
    return ((s > 0) - (s < 0)) == ((top > 0) - (top < 0)) ? s : top;
}

/* h = u0·v1 − u1·v0 exactly (up to 4 components). */
static int cross_exp(double u0, double u1, double v0, double v1, double *h)
{
    double p[2], q[2];
    int np = prod_exp(u0, v1, p), nq = prod_exp(-u1, v0, q);
    return exp_sum(np, p, nq, q, h);
}

/* h = e·(x² + y² [+ z²]) exactly, dims = 2 or 3 (up to 4·dims·elen components).
 * t: scratch of (2 + 4·dims)·elen doubles. The lift is formed first (exactly, then
 * compressed to a few components), so e is scaled once per component of the lift rather
 * than twice per coordinate. */
static int exp_scale_lift(int elen, const double *e, const double *p, int dims, double *t,
                          double *h)
{
    double sq[2], lift[6], prev[6], *acc = t + 2 * elen;
    int nl = prod_exp(p[0], p[0], lift), c, j, nh;
    for (c = 1; c < dims; c++) {
        int ns = prod_exp(p[c], p[c], sq);
        for (j = 0; j < nl; j++)
            prev[j] = lift[j];
        nl = exp_sum(nl, prev, ns, sq, lift);
    }
    nl = exp_compress(nl, lift);
    nh = exp_scale(elen, e, lift[0], h);
    for (j = 1; j < nl; j++) {
        int nt = exp_scale(elen, e, lift[j], t), i;
        for (i = 0; i < nh; i++)
            acc[i] = h[i];
        nh = exp_sum(nh, acc, nt, t, h);
    }
    return nh;
}

/* r = the n − 1 points of p other than p[skip], in order. */
static void all_but(const double *const *p, int n, int skip, const double **r)
{
    int k, m = 0;
    for (k = 0; k < n; k++)
        if (k != skip)
            r[m++] = p[k];
}

/* ---- orient2d ------------------------------------------------------------------------- */

/* det[[ax ay 1]; [bx by 1]; [cx cy 1]] of the raw coordinates (up to 12 components). */
static int orient2d_exact_exp(const double *a, const double *b, const double *c, double *h)
{
    double ab[4], bc[4], ca[4], t[8];
    int nab = cross_exp(a[0], a[1], b[0], b[1], ab), nbc = cross_exp(b[0], b[1], c[0], c[1], bc);
    int nca = cross_exp(c[0], c[1], a[0], a[1], ca), nt = exp_sum(nab, ab, nbc, bc, t);
    return exp_sum(nt, t, nca, ca, h);
}

static double orient2d_adapt(const double *a, const double *b, const double *c, double detsum)
{
    double acx = a[0] - c[0], bcx = b[0] - c[0], acy = a[1] - c[1], bcy = b[1] - c[1];
    double B[4], det, fin[12];
    int n = cross_exp(acx, acy, bcx, bcy, B);
    det = exp_value(n, B);
    if (det >= CCW_B * detsum || -det >= CCW_B * detsum)
        return det;
    if (two_diff_tail(a[0], c[0], acx) == 0.0 && two_diff_tail(b[0], c[0], bcx) == 0.0 &&
        two_diff_tail(a[1], c[1], acy) == 0.0 && two_diff_tail(b[1], c[1], bcy) == 0.0)
        return det;
    n = orient2d_exact_exp(a, b, c, fin);
    return exp_value(n, fin);
}

double svam_orient2d(const double a[2], const double b[2], const double c[2])
{
    double detleft = (a[0] - c[0]) * (b[1] - c[1]);
    double detright = (a[1] - c[1]) * (b[0] - c[0]);
    double det = detleft - detright, detsum;
    /* Opposite (or zero) signs of the two products cannot cancel: the sign is exact. */
    if (detleft > 0.0) {
        if (detright <= 0.0)
            return det;
        detsum = detleft + detright;
    } else if (detleft < 0.0) {
        if (detright >= 0.0)
            return det;
        detsum = -detleft - detright;
    } else {
        return det;
    }
    if (det >= CCW_A * detsum || -det >= CCW_A * detsum)
        return det;
    return orient2d_adapt(a, b, c, detsum);
}

/* ---- Exact reductions for points that share coordinates --------------------------------
 * Samples of faces parallel to a coordinate plane, and of surfaces swept along an axis
 * (box faces, cylinder caps and sides), make determinants vanish exactly. The filters
 * cannot decide those and the expansions then pay full price for a zero. When points
 * share coordinates exactly, a cofactor expansion along the column (or row) that is zero
 * but for one entry factors the determinant exactly into a difference of two coordinates
 * and a 2D determinant:
 *   a, b, c with coordinate k equal, d not:  orient3d(a,b,c,d) = (d_k − a_k)·orient2d(a',b',c')
 *   a, b differing only in coordinate k:      orient3d(a,b,c,d) = (b_k − a_k)·orient2d(a',c',d')
 *   a, b, c, d with coordinate k equal, e not:
 *                                 insphere(a,b,c,d,e) = −(e_k − a_k)·incircle(a',b',c',d')
 * (public signs), where p' = (p_{k+1}, p_{k+2}) with indices mod 3: in that cyclic order
 * every cofactor sign is +. Other orders are brought to these by swaps (each flips the
 * sign). The difference of two doubles is 0 exactly when they are equal, so its sign is
 * exact; the 2D determinants are exact. */

/* x·y with the exact sign of the product of x and y (no underflow to 0). */
static double signed_product(double x, double y)
{
    double r = x * y;
    if (r == 0.0 && x != 0.0 && y != 0.0)
        r = (x > 0.0) == (y > 0.0) ? DBL_MIN : -DBL_MIN;
    return r;
}

static void project(const double *p, int k, double q[2])
{
    q[0] = p[(k + 1) % 3];
    q[1] = p[(k + 2) % 3];
}

/* Swap q[i] and q[j]; the factor (−1 or 1) that keeps an alternating function's value. */
static double swap_pts(const double **q, int i, int j)
{
    const double *t = q[i];
    if (i == j)
        return 1.0;
    q[i] = q[j];
    q[j] = t;
    return -1.0;
}

/* Of the n points q, the index of the only one whose coordinate k differs from the
 * others' (which are all equal), n if all n are equal, -1 otherwise. */
static int odd_one(const double *const *q, int n, int k)
{
    int i, same = 0, odd = -1;
    for (i = 1; i < n; i++) {
        if (q[i][k] == q[0][k])
            same++;
        else
            odd = i;
    }
    if (same == n - 1)
        return n;
    if (same == n - 2)
        return odd;
    if (same != 0)
        return -1;
    for (i = 2; i < n; i++)
        if (q[i][k] != q[1][k])
            return -1;
    return 0;
}

/* Are four of the n points q (dims coordinates) the corners of a rectangle with sides
 * along an axis k: (u, s), (u, t), (v, s), (v, t) with u, v the other coordinates and s, t
 * coordinate k? Such points are coplanar and cocircular, so every lifted determinant
 * containing the four vanishes: a rectangle needs no arithmetic at all. Grids on faces and
 * surfaces swept along an axis are full of them, also in planes that are not parallel to
 * a coordinate plane. Found as two disjoint pairs of points that differ in coordinate k
 * only, with the same two values of it. */
static int axis_rectangle(const double *const *q, int n, int dims)
{
    int pa[10], pb[10], pk[10], np = 0, i, j, full = (1 << dims) - 1;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++) {
            int ne = 0, k; /* bit k: coordinate k differs */
            for (k = 0; k < dims; k++)
                ne |= (q[i][k] != q[j][k]) << k;
            if (ne == 0 || (ne & (ne - 1)) != 0 || ne > full)
                continue; /* equal, or differing in more than one coordinate */
            pa[np] = i, pb[np] = j, pk[np++] = ne == 1 ? 0 : ne == 2 ? 1 : 2;
        }
    for (i = 0; i < np; i++)
        for (j = i + 1; j < np; j++) {
            const double *a = q[pa[i]], *b = q[pb[i]], *c = q[pa[j]], *d = q[pb[j]];
            int k = pk[i];
            if (pk[j] != k || pa[j] == pa[i] || pa[j] == pb[i] || pb[j] == pa[i] ||
                pb[j] == pb[i])
                continue;
            if ((a[k] == c[k] && b[k] == d[k]) || (a[k] == d[k] && b[k] == c[k]))
                return 1;
        }
    return 0;
}

/* The public orient3d(a, b, c, d) in *r if a reduction applies (returns 1), else 0. */
static int orient3d_reduce(const double *a, const double *b, const double *c, const double *d,
                           double *r)
{
    const double *q[4];
    double u[2], v[2], w[2], s;
    int k, i, j, o;
    q[0] = a, q[1] = b, q[2] = c, q[3] = d;
    for (k = 0; k < 3; k++) {
        o = odd_one(q, 4, k);
        if (o == 4) {
            *r = 0.0;
            return 1;
        }
        if (o >= 0) {
            s = swap_pts(q, o, 3);
            project(q[0], k, u), project(q[1], k, v), project(q[2], k, w);
            *r = s * signed_product(q[3][k] - q[0][k], svam_orient2d(u, v, w));
            return 1;
        }
    }
    for (i = 0; i < 4; i++)
        for (j = i + 1; j < 4; j++)
            for (k = 0; k < 3; k++) {
                int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
                if (q[i][k1] != q[j][k1] || q[i][k2] != q[j][k2])
                    continue;
                s = swap_pts(q, 0, i);
                s *= swap_pts(q, 1, j);
                project(q[0], k, u), project(q[2], k, v), project(q[3], k, w);
                *r = s * signed_product(q[1][k] - q[0][k], svam_orient2d(u, v, w));
                return 1;
            }
    return 0;
}

/* How the insphere of p[0..4] factors: 0 not at all; 1 all five share coordinate *k
 * (coplanar: 0); 2 all but p[*odd] share coordinate *k; 3 four of them are the corners
 * of an axis rectangle (0). */
static int insphere_factor(const double *const p[5], int *k, int *odd)
{
    for (*k = 0; *k < 3; (*k)++) {
        *odd = odd_one(p, 5, *k);
        if (*odd == 5)
            return 1;
        if (*odd >= 0)
            return 2;
    }
    return axis_rectangle(p, 5, 3) ? 3 : 0;
}

/* The public insphere of p[0..4] in *r if a reduction applies (returns 1), else 0. */
static int insphere_reduce(const double *const p[5], double *r)
{
    const double *q[5];
    double u[4][2], s;
    int k, i, odd, how = insphere_factor(p, &k, &odd);
    if (how != 2) {
        *r = 0.0;
        return how != 0;
    }
    for (i = 0; i < 5; i++)
        q[i] = p[i];
    s = swap_pts(q, odd, 4);
    for (i = 0; i < 4; i++)
        project(q[i], k, u[i]);
    *r = -s * signed_product(q[4][k] - q[0][k], svam_incircle(u[0], u[1], u[2], u[3]));
    return 1;
}

/* ---- orient3d (Shewchuk's sign: det[a−d; b−d; c−d]) ----------------------------------- */

/* det[[px py pz]; [qx qy qz]; [rx ry rz]] of raw coordinates (up to 24 components). */
static int det3_exp(const double *p, const double *q, const double *r, double *h)
{
    double m[4], t1[8], t2[8], t3[8], t12[16];
    int n1, n2, n3, n12;
    n1 = exp_scale(cross_exp(q[0], q[1], r[0], r[1], m), m, p[2], t1);
    n2 = exp_scale(cross_exp(p[0], p[1], r[0], r[1], m), m, -q[2], t2);
    n3 = exp_scale(cross_exp(p[0], p[1], q[0], q[1], m), m, r[2], t3);
    n12 = exp_sum(n1, t1, n2, t2, t12);
    return exp_sum(n12, t12, n3, t3, h);
}

/* det[[x y z 1]] of the four rows p[0..3] = det[p0−p3; p1−p3; p2−p3] (up to 96). */
static int det4_exp(const double *const p[4], double *h)
{
    double d[4][24], s01[48], s23[48];
    int n[4], i, k;
    for (i = 0; i < 4; i++) {
        const double *r[3];
        all_but(p, 4, i, r);
        n[i] = exp_compress(det3_exp(r[0], r[1], r[2], d[i]), d[i]);
        if (i % 2 == 0) /* cofactor sign along the column of ones: (−1)^(i+4) with i 1-based */
            exp_negate(n[i], d[i]);
    }
    i = exp_sum(n[0], d[0], n[1], d[1], s01);
    k = exp_sum(n[2], d[2], n[3], d[3], s23);
    return exp_sum(i, s01, k, s23, h);
}

static double orient3d_adapt(const double *a, const double *b, const double *c, const double *d,
                             double permanent)
{
    double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
    double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
    double adz = a[2] - d[2], bdz = b[2] - d[2], cdz = c[2] - d[2];
    double m[4], t1[8], t2[8], t3[8], t12[16], fin[96], det;
    const double *p[4];
    int n1, n2, n3, n;
    n1 = exp_scale(cross_exp(bdx, bdy, cdx, cdy, m), m, adz, t1);
    n2 = exp_scale(cross_exp(cdx, cdy, adx, ady, m), m, bdz, t2);
    n3 = exp_scale(cross_exp(adx, ady, bdx, bdy, m), m, cdz, t3);
    n = exp_sum(n1, t1, n2, t2, t12);
    n = exp_sum(n, t12, n3, t3, fin);
    det = exp_value(n, fin);
    if (det >= O3D_B * permanent || -det >= O3D_B * permanent)
        return det;
    if (two_diff_tail(a[0], d[0], adx) == 0.0 && two_diff_tail(b[0], d[0], bdx) == 0.0 &&
        two_diff_tail(c[0], d[0], cdx) == 0.0 && two_diff_tail(a[1], d[1], ady) == 0.0 &&
        two_diff_tail(b[1], d[1], bdy) == 0.0 && two_diff_tail(c[1], d[1], cdy) == 0.0 &&
        two_diff_tail(a[2], d[2], adz) == 0.0 && two_diff_tail(b[2], d[2], bdz) == 0.0 &&
        two_diff_tail(c[2], d[2], cdz) == 0.0)
        return det;
    p[0] = a, p[1] = b, p[2] = c, p[3] = d;
    n = det4_exp(p, fin);
    return exp_value(n, fin);
}

static double orient3d_shewchuk(const double *a, const double *b, const double *c,
                                const double *d)
{
    double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
    double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
    double adz = a[2] - d[2], bdz = b[2] - d[2], cdz = c[2] - d[2];
    double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
    double cdxady = cdx * ady, adxcdy = adx * cdy;
    double adxbdy = adx * bdy, bdxady = bdx * ady;
    double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
    double permanent = (fabs(bdxcdy) + fabs(cdxbdy)) * fabs(adz) +
                       (fabs(cdxady) + fabs(adxcdy)) * fabs(bdz) +
                       (fabs(adxbdy) + fabs(bdxady)) * fabs(cdz);
    double pub;
    if (det > O3D_A * permanent || -det > O3D_A * permanent)
        return det;
    if (orient3d_reduce(a, b, c, d, &pub))
        return -pub;
    return orient3d_adapt(a, b, c, d, permanent);
}

double svam_orient3d(const double a[3], const double b[3], const double c[3], const double d[3])
{
    /* det[b−a; c−a; d−a] = −det[a−d; b−d; c−d] */
    return -orient3d_shewchuk(a, b, c, d);
}

/* ---- Lifted determinants ------------------------------------------------------------------
 * det[[coords, |p|², 1]] over n rows, expanded along the lifted column: Σ_i ± |p_i|²·minor_i,
 * where minor_i is the [coords, 1] determinant of the other rows (in order) and the sign
 * of row i is − when i % 2 == neg_parity. */

/* minors: n minors of stride maxm, minor i (length mlen[i], compressed) belonging to row i.
 * scratch holds (2 + 8·dims)·maxm doubles, acc0 and acc1 each n·4·dims·maxm. Returns the
 * length of the result, which is left in acc0. */
static int lifted_det_exp(const double *const *p, int n, int dims, int neg_parity,
                          const double *minors, const int *mlen, int maxm, double *scratch,
                          double *acc0, double *acc1)
{
    double *t = scratch, *w = t + (2 + 4 * dims) * maxm;
    double *acc[2];
    int i, k, nacc = 0, cur = 0;
    acc[0] = acc0, acc[1] = acc1;
    for (i = 0; i < n; i++) {
        int nw = exp_scale_lift(mlen[i], minors + i * maxm, p[i], dims, t, w);
        nw = exp_compress(nw, w);
        if (i % 2 == neg_parity)
            exp_negate(nw, w);
        if (i == 0) {
            for (k = 0; k < nw; k++)
                acc[0][k] = w[k];
            nacc = nw;
        } else {
            nacc = exp_sum(nacc, acc[cur], nw, w, acc[1 - cur]);
            cur = 1 - cur;
        }
    }
    if (cur == 1)
        for (k = 0; k < nacc; k++)
            acc0[k] = acc1[k];
    return nacc;
}

/* ---- incircle ------------------------------------------------------------------------- */

/* det[[x y x²+y² 1]] of the four rows p[0..3] (up to 384 components, in h; acc: another
 * 384); equals incircle. The sign of row i along the lifted column is (−1)^i. */
static int incircle_exact_exp(const double *const p[4], double *h, double *acc)
{
    double minors[4 * 12], scratch[(2 + 16) * 12];
    int mlen[4], i;
    for (i = 0; i < 4; i++) {
        const double *r[3];
        all_but(p, 4, i, r);
        mlen[i] = exp_compress(orient2d_exact_exp(r[0], r[1], r[2], minors + 12 * i),
                               minors + 12 * i);
    }
    return lifted_det_exp(p, 4, 2, 1, minors, mlen, 12, scratch, h, acc);
}

/* lift(a)·(b×c) + ... of the rounded differences, exactly (up to 96 components). */
static int incircle_b_exp(const double dx[3], const double dy[3], double *h)
{
    double m[4], t[40], w[3][32], s[64];
    int i, n[3], ns;
    for (i = 0; i < 3; i++) {
        int j = (i + 1) % 3, k = (i + 2) % 3;
        double lift[2];
        lift[0] = dx[i], lift[1] = dy[i];
        n[i] = exp_scale_lift(cross_exp(dx[j], dy[j], dx[k], dy[k], m), m, lift, 2, t, w[i]);
    }
    ns = exp_sum(n[0], w[0], n[1], w[1], s);
    return exp_sum(ns, s, n[2], w[2], h);
}

static double incircle_adapt(const double *a, const double *b, const double *c, const double *d,
                             double permanent)
{
    double dx[3], dy[3], fin[384], acc[384], det;
    const double *p[4];
    int i, n, exact_diffs = 1;
    p[0] = a, p[1] = b, p[2] = c, p[3] = d;
    for (i = 0; i < 3; i++) {
        dx[i] = p[i][0] - d[0];
        dy[i] = p[i][1] - d[1];
        if (two_diff_tail(p[i][0], d[0], dx[i]) != 0.0 || two_diff_tail(p[i][1], d[1], dy[i]) != 0.0)
            exact_diffs = 0;
    }
    n = incircle_b_exp(dx, dy, fin);
    det = exp_value(n, fin);
    if (exact_diffs || det >= ICC_B * permanent || -det >= ICC_B * permanent)
        return det;
    n = incircle_exact_exp(p, fin, acc);
    return exp_value(n, fin);
}

double svam_incircle(const double a[2], const double b[2], const double c[2], const double d[2])
{
    double adx = a[0] - d[0], bdx = b[0] - d[0], cdx = c[0] - d[0];
    double ady = a[1] - d[1], bdy = b[1] - d[1], cdy = c[1] - d[1];
    double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy, alift = adx * adx + ady * ady;
    double cdxady = cdx * ady, adxcdy = adx * cdy, blift = bdx * bdx + bdy * bdy;
    double adxbdy = adx * bdy, bdxady = bdx * ady, clift = cdx * cdx + cdy * cdy;
    double det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) + clift * (adxbdy - bdxady);
    double permanent = (fabs(bdxcdy) + fabs(cdxbdy)) * alift +
                       (fabs(cdxady) + fabs(adxcdy)) * blift +
                       (fabs(adxbdy) + fabs(bdxady)) * clift;
    const double *q[4];
    if (det > ICC_A * permanent || -det > ICC_A * permanent)
        return det;
    q[0] = a, q[1] = b, q[2] = c, q[3] = d;
    if (axis_rectangle(q, 4, 2))
        return 0.0;
    return incircle_adapt(a, b, c, d, permanent);
}

/* ---- insphere (Shewchuk's sign: det[a−e, |a−e|²; b−e, ...; d−e, ...]) ------------------- */

/* The ten 3×3 [x y z] minors of five points, built once from the ten 2×2 [x y] minors:
 * d3[t] for the t-th triple i < j < k in lexicographic order. */
static void triple_minors(const double *const p[5], double d3[10][24], int n3[10])
{
    double xy[5][5][4], t1[8], t2[8], t3[8], t12[16];
    int nxy[5][5], i, j, k, t = 0;
    for (i = 0; i < 5; i++)
        for (j = i + 1; j < 5; j++)
            nxy[i][j] = cross_exp(p[i][0], p[i][1], p[j][0], p[j][1], xy[i][j]);
    for (i = 0; i < 5; i++)
        for (j = i + 1; j < 5; j++)
            for (k = j + 1; k < 5; k++, t++) {
                int n1 = exp_scale(nxy[j][k], xy[j][k], p[i][2], t1);
                int n2 = exp_scale(nxy[i][k], xy[i][k], -p[j][2], t2);
                int n3_ = exp_scale(nxy[i][j], xy[i][j], p[k][2], t3);
                int n12 = exp_sum(n1, t1, n2, t2, t12);
                n3[t] = exp_compress(exp_sum(n12, t12, n3_, t3, d3[t]), d3[t]);
            }
}

static int triple_index(int i, int j, int k)
{
    static const int first[5] = {0, 6, 9, 10, 10}; /* triples starting with i */
    int t = first[i];
    int a, b;
    for (a = i + 1; a < 5; a++)
        for (b = a + 1; b < 5; b++) {
            if (a == j && b == k)
                return t;
            t++;
        }
    return -1;
}

/* det[[x y z |p|² 1]] of the five rows p[0..4] (up to 5760 components, in h; acc: another
 * 5760); equals the Shewchuk-signed insphere. Along the lifted column the sign of row i is
 * (−1)^(i+3); the minor of row i is det[[x y z 1]] of the other four rows r0..r3, which
 * is Σ_m (−1)^(m+1)·det3(rows except r_m). */
static int insphere_exact_exp(const double *const p[5], double *h, double *acc)
{
    double d3[10][24], minors[5 * 96], s01[48], s23[48], scratch[(2 + 24) * 96];
    int n3[10], mlen[5], i, k;
    triple_minors(p, d3, n3);
    for (i = 0; i < 5; i++) {
        int r[4], m = 0, c[4], nt[4], n01, n23;
        double t[4][24];
        for (k = 0; k < 5; k++)
            if (k != i)
                r[m++] = k;
        c[0] = triple_index(r[1], r[2], r[3]);
        c[1] = triple_index(r[0], r[2], r[3]);
        c[2] = triple_index(r[0], r[1], r[3]);
        c[3] = triple_index(r[0], r[1], r[2]);
        for (m = 0; m < 4; m++) {
            for (k = 0; k < n3[c[m]]; k++)
                t[m][k] = (m % 2 == 0) ? -d3[c[m]][k] : d3[c[m]][k];
            nt[m] = n3[c[m]];
        }
        n01 = exp_sum(nt[0], t[0], nt[1], t[1], s01);
        n23 = exp_sum(nt[2], t[2], nt[3], t[3], s23);
        mlen[i] = exp_compress(exp_sum(n01, s01, n23, s23, minors + 96 * i), minors + 96 * i);
    }
    return lifted_det_exp(p, 5, 3, 0, minors, mlen, 96, scratch, h, acc);
}

/* Σ ± lift_i · minor_i of the rounded differences, exactly (up to 1152 components). */
static int insphere_b_exp(const double dx[4], const double dy[4], const double dz[4], double *h)
{
    /* M = Σ_i (−1)^(i+1)·lift_i·det3[rows except i] (i 0-based), each det3 expanded
     * along z. */
    double m[4], t[8][24], minor[24], s[336], w[4][288], s01[576], s23[576];
    int i, n[4], a, b;
    for (i = 0; i < 4; i++) {
        int r[3], q = 0, c, nt[3], ns;
        double lift[3];
        for (c = 0; c < 4; c++)
            if (c != i)
                r[q++] = c;
        /* det3 of rows r0 r1 r2 by expansion along z */
        nt[0] = exp_scale(cross_exp(dx[r[1]], dy[r[1]], dx[r[2]], dy[r[2]], m), m, dz[r[0]], t[0]);
        nt[1] = exp_scale(cross_exp(dx[r[0]], dy[r[0]], dx[r[2]], dy[r[2]], m), m, -dz[r[1]], t[1]);
        nt[2] = exp_scale(cross_exp(dx[r[0]], dy[r[0]], dx[r[1]], dy[r[1]], m), m, dz[r[2]], t[2]);
        ns = exp_sum(nt[0], t[0], nt[1], t[1], t[3]);
        ns = exp_compress(exp_sum(ns, t[3], nt[2], t[2], minor), minor);
        lift[0] = dx[i], lift[1] = dy[i], lift[2] = dz[i];
        n[i] = exp_compress(exp_scale_lift(ns, minor, lift, 3, s, w[i]), w[i]);
        if (i % 2 == 0)
            exp_negate(n[i], w[i]);
    }
    a = exp_sum(n[0], w[0], n[1], w[1], s01);
    b = exp_sum(n[2], w[2], n[3], w[3], s23);
    return exp_sum(a, s01, b, s23, h);
}

static double insphere_adapt(const double *const p[5], double permanent)
{
    double dx[4], dy[4], dz[4], fin[1152], det;
    const double *e = p[4];
    int i, n, exact_diffs = 1;
    for (i = 0; i < 4; i++) {
        dx[i] = p[i][0] - e[0];
        dy[i] = p[i][1] - e[1];
        dz[i] = p[i][2] - e[2];
        if (two_diff_tail(p[i][0], e[0], dx[i]) != 0.0 ||
            two_diff_tail(p[i][1], e[1], dy[i]) != 0.0 ||
            two_diff_tail(p[i][2], e[2], dz[i]) != 0.0)
            exact_diffs = 0;
    }
    n = insphere_b_exp(dx, dy, dz, fin);
    det = exp_value(n, fin);
    if (exact_diffs || det >= ISP_B * permanent || -det >= ISP_B * permanent)
        return det;
    {
        double big[5760], scratch[5760];
        n = insphere_exact_exp(p, big, scratch);
        return exp_value(n, big);
    }
}

static double insphere_shewchuk(const double *a, const double *b, const double *c,
                                const double *d, const double *e)
{
    double aex = a[0] - e[0], bex = b[0] - e[0], cex = c[0] - e[0], dex = d[0] - e[0];
    double aey = a[1] - e[1], bey = b[1] - e[1], cey = c[1] - e[1], dey = d[1] - e[1];
    double aez = a[2] - e[2], bez = b[2] - e[2], cez = c[2] - e[2], dez = d[2] - e[2];
    double aexbey = aex * bey, bexaey = bex * aey, bexcey = bex * cey, cexbey = cex * bey;
    double cexdey = cex * dey, dexcey = dex * cey, dexaey = dex * aey, aexdey = aex * dey;
    double aexcey = aex * cey, cexaey = cex * aey, bexdey = bex * dey, dexbey = dex * bey;
    double ab = aexbey - bexaey, bc = bexcey - cexbey, cd = cexdey - dexcey;
    double da = dexaey - aexdey, ac = aexcey - cexaey, bd = bexdey - dexbey;
    double abc = aez * bc - bez * ac + cez * ab, bcd = bez * cd - cez * bd + dez * bc;
    double cda = cez * da + dez * ac + aez * cd, dab = dez * ab + aez * bd + bez * da;
    double alift = aex * aex + aey * aey + aez * aez, blift = bex * bex + bey * bey + bez * bez;
    double clift = cex * cex + cey * cey + cez * cez, dlift = dex * dex + dey * dey + dez * dez;
    double det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
    double pab = fabs(aexbey) + fabs(bexaey), pbc = fabs(bexcey) + fabs(cexbey);
    double pcd = fabs(cexdey) + fabs(dexcey), pda = fabs(dexaey) + fabs(aexdey);
    double pac = fabs(aexcey) + fabs(cexaey), pbd = fabs(bexdey) + fabs(dexbey);
    double az = fabs(aez), bz = fabs(bez), cz = fabs(cez), dz = fabs(dez);
    double permanent = (pcd * bz + pbd * cz + pbc * dz) * alift +
                       (pda * cz + pac * dz + pcd * az) * blift +
                       (pab * dz + pbd * az + pda * bz) * clift +
                       (pbc * az + pac * bz + pab * cz) * dlift;
    const double *p[5];
    double pub;
    if (det > ISP_A * permanent || -det > ISP_A * permanent)
        return det;
    p[0] = a, p[1] = b, p[2] = c, p[3] = d, p[4] = e;
    if (insphere_reduce(p, &pub))
        return -pub;
    return insphere_adapt(p, permanent);
}

double svam_insphere(const double a[3], const double b[3], const double c[3], const double d[3],
                     const double e[3])
{
    return -insphere_shewchuk(a, b, c, d, e);
}

/* ---- Signs ---------------------------------------------------------------------------- */

static int sgn(double x) { return (x > 0.0) - (x < 0.0); }

int svam_orient2d_sign(const double a[2], const double b[2], const double c[2])
{
    return sgn(svam_orient2d(a, b, c));
}

int svam_orient3d_sign(const double a[3], const double b[3], const double c[3], const double d[3])
{
    return sgn(svam_orient3d(a, b, c, d));
}

int svam_incircle_sign(const double a[2], const double b[2], const double c[2], const double d[2])
{
    return sgn(svam_incircle(a, b, c, d));
}

int svam_insphere_sign(const double a[3], const double b[3], const double c[3],
                       const double d[3], const double e[3])
{
    return sgn(svam_insphere(a, b, c, d, e));
}

/* ---- Symbolic perturbation ------------------------------------------------------------ */

/* order[] = 0..4 by increasing id: by decreasing perturbation of the lift. */
void svam__id_order(const uint64_t id[5], int order[5])
{
    int i, j;
    for (i = 0; i < 5; i++) {
        for (j = i; j > 0 && id[order[j - 1]] > id[i]; j--)
            order[j] = order[j - 1];
        order[j] = i;
    }
}

/* svam_insphere_sos given s, the exact sign of the unperturbed insphere. */
static int insphere_sos_given(const double *const p[5], const uint64_t id[5], int s)
{
    int order[5], i;
    if (s != 0)
        return s;
    svam__id_order(id, order);
    /* Perturbed D5 = D5 + Σ δ_k·cof_k with cof_k = (−1)^k·orient3d(others) and the public
     * insphere = −D5: the largest lift with a nonzero cofactor decides. */
    for (i = 0; i < 5; i++) {
        const double *r[4];
        int k = order[i], o;
        all_but(p, 5, k, r);
        o = svam_orient3d_sign(r[0], r[1], r[2], r[3]);
        if (o != 0)
            return (k % 2 == 0) ? -o : o;
    }
    return 0;
}

int svam_insphere_sos(const double *const p[5], const uint64_t id[5])
{
    return insphere_sos_given(p, id, svam_insphere_sign(p[0], p[1], p[2], p[3], p[4]));
}

int svam__insphere_sos_factored(const double *const p[5], const uint64_t id[5], int *s)
{
    double r;
    if (!insphere_reduce(p, &r))
        return 0;
    *s = insphere_sos_given(p, id, sgn(r));
    return 1;
}

/* An axis along which the normal of the triangle abc has a nonzero component, or -1. */
static int normal_axis(const double *a, const double *b, const double *c)
{
    int k;
    for (k = 0; k < 3; k++) {
        int u = (k + 1) % 3, v = (k + 2) % 3;
        double pa[2], pb[2], pc[2];
        pa[0] = a[u], pa[1] = a[v], pb[0] = b[u], pb[1] = b[v], pc[0] = c[u], pc[1] = c[v];
        if (svam_orient2d(pa, pb, pc) != 0.0)
            return k;
    }
    return -1;
}

int svam_incircle3d_sos(const double *const p[4], const uint64_t id[4])
{
    double q[3];
    const double *r[5];
    uint64_t rid[5];
    int k, side;
    if (svam_orient3d_sign(p[0], p[1], p[2], p[3]) != 0)
        return 0;
    k = normal_axis(p[0], p[1], p[2]);
    if (k < 0)
        return 0;
    /* Any point off the plane will do: move p0 along the axis the plane is not parallel to. */
    q[0] = p[0][0], q[1] = p[0][1], q[2] = p[0][2];
    q[k] = fabs(q[k]) >= 1.0 ? 2.0 * q[k] : q[k] + 1.0;
    side = svam_orient3d_sign(p[0], p[1], p[2], q);
    r[0] = p[0], r[1] = p[1], r[2] = p[2], r[3] = q, r[4] = p[3];
    rid[0] = id[0], rid[1] = id[1], rid[2] = id[2], rid[3] = UINT64_MAX, rid[4] = id[3];
    return side * svam_insphere_sos(r, rid);
}
