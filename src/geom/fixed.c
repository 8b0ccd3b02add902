/* geom/fixed.c — exact orient3d and perturbed insphere of points with integer
 * coordinates at one power-of-two scale, in fixed-width 64-bit limbs (the Delaunay code's
 * first exact stage, before the expansions of predicates.c).
 * Based on: exact integer evaluation of the determinants (their bounds below) and the
 * perturbation of predicates.c (Devillers & Teillaud 2011; Edelsbrunner & Mücke 1990),
 * applied to the same cofactors. */
#include "geom/limbs.h"
#include "geom/predicates_internal.h"
#include "svam/predicates.h"
#include <math.h>

typedef svam__limb limb;

/* Samples of grids and surfaces mostly have coordinates that are integers at one common
 * power-of-two scale with at most 62 significant bits (see svam__fixed_scale). Their
 * differences are then exact in int64 and every determinant is an exact integer of at most
 * 317 bits, evaluated here in fixed-width two's complement with 64-bit limbs
 * (geom/limbs.h): a few dozen limb products, where the expansions cost thousands of
 * operations on an exact zero (and the cofactors the perturbation needs come as a
 * by-product). Two's complement sums are
 * exact modulo 2^(64·n), so only the final value of each quantity has to fit its width.
 * Bounds, with D = 2^62 ≥ |difference|: 2×2 minors < 2^125 (2 limbs), 3×3 minors
 * < 6·D³ < 2^189 (3 limbs), sums of four 3×3 minors (orient3d of the four first rows)
 * < 2^191 (3 limbs), lifts < 3·D² < 2^126 (2 limbs), insphere < 4·3D²·6D³ < 2^317 (5). */

void svam__mul_limb_halves(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    svam__limb_mul_halves(a, b, hi, lo);
}

void svam__mul_limb(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo)
{
    svam__limb_mul(a, b, hi, lo);
}

/* Signed 128-bit values (two's complement hi·2^64 + lo): products of two int64 and
 * their sums, the bulk of the 2×2 and 3×3 minors. */
typedef struct fx128 {
    limb lo, hi;
} fx128;

/* a·b as unsigned 128-bit products, corrected for the signs (a two's complement x reads
 * as x + 2^64 when negative). */
static fx128 fx_mul64_portable(int64_t a, int64_t b)
{
    fx128 r;
    svam__limb_mul((limb)a, (limb)b, &r.hi, &r.lo);
    r.hi -= (svam__limb_neg_mask((limb)a) & (limb)b) + (svam__limb_neg_mask((limb)b) & (limb)a);
    return r;
}

void svam__mul_s64_portable(int64_t a, int64_t b, uint64_t *hi, uint64_t *lo)
{
    fx128 r = fx_mul64_portable(a, b);
    *hi = r.hi, *lo = r.lo;
}

#if defined(SVAM__HAVE_U128)
__extension__ typedef __int128 svam__s128;

static svam__u128 fx_join(fx128 a) { return (svam__u128)a.hi << 64 | a.lo; }

static fx128 fx_split(svam__u128 x)
{
    fx128 r;
    r.lo = (limb)x, r.hi = (limb)(x >> 64);
    return r;
}

static fx128 fx_mul64(int64_t a, int64_t b) { return fx_split((svam__u128)((svam__s128)a * b)); }
static fx128 fx_add128(fx128 a, fx128 b) { return fx_split(fx_join(a) + fx_join(b)); }
static fx128 fx_sub128(fx128 a, fx128 b) { return fx_split(fx_join(a) - fx_join(b)); }
#else
#define fx_mul64 fx_mul64_portable

static fx128 fx_add128(fx128 a, fx128 b)
{
    limb c = 0;
    a.lo = svam__limb_adc(a.lo, b.lo, &c);
    a.hi = svam__limb_adc(a.hi, b.hi, &c);
    return a;
}

static fx128 fx_sub128(fx128 a, fx128 b)
{
    limb c = 0;
    a.lo = svam__limb_sbb(a.lo, b.lo, &c);
    a.hi = svam__limb_sbb(a.hi, b.hi, &c);
    return a;
}
#endif

void svam__mul_s64(int64_t a, int64_t b, uint64_t *hi, uint64_t *lo)
{
    fx128 r = fx_mul64(a, b);
    *hi = r.hi, *lo = r.lo;
}

/* r = a·b − c·d (2 limbs) for signed a..d. */
static void fx_cross(int64_t a, int64_t b, int64_t c, int64_t d, limb r[2])
{
    fx128 m = fx_sub128(fx_mul64(a, b), fx_mul64(c, d));
    r[0] = m.lo, r[1] = m.hi;
}

/* The int64 whose two's complement is x (portable: no out-of-range conversion). */
static int64_t fx_s64(limb x)
{
    return x >> 63 ? -(int64_t)(~x) - 1 : (int64_t)x;
}

/* r = L·M mod 2^(64·(n + 2)) for L >= 0 (2 limbs) and signed M (n <= 3 limbs). */
static void fx_mul_2xn(const limb L[2], const limb *M, int n, limb *r)
{
    limb c, mm = svam__limb_neg_mask(M[n - 1]);
    int i, j;
    for (i = 0; i < n + 2; i++)
        r[i] = 0;
    for (i = 0; i < 2; i++) {
        limb carry = 0;
        for (j = 0; j < n; j++) {
            limb hi, lo;
            svam__limb_mul(L[i], M[j], &hi, &lo);
            lo += carry;
            hi += lo < carry;
            r[i + j] += lo;
            hi += r[i + j] < lo;
            carry = hi; /* a·b + 2(2^64 − 1) < 2^128: no carry out of hi */
        }
        r[i + n] = carry;
    }
    c = 0; /* − [M < 0]·L·2^(64·n) */
    r[n] = svam__limb_sbb(r[n], mm & L[0], &c);
    r[n + 1] = svam__limb_sbb(r[n + 1], mm & L[1], &c);
}

/* L = Σ c[k]² over dims <= 3 coordinates (|c[k]| <= 2^62: L < 2^126, 2 limbs). */
static void fx_lift(const int64_t *c, int dims, limb L[2])
{
    limb sq[2];
    int k;
    L[0] = L[1] = 0;
    for (k = 0; k < dims; k++) {
        limb a = (limb)(c[k] < 0 ? -c[k] : c[k]);
        svam__limb_mul(a, a, &sq[1], &sq[0]);
        svam__limbs_add(L, sq, 2);
    }
}

/* The 2×2 minors x_i·y_j − x_j·y_i (i < j < n) at m[4·i + j]. */
static void fx_minors2(const int64_t *x, const int64_t *y, int n, limb m[16][2])
{
    int i, j;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++)
            fx_cross(x[i], y[j], x[j], y[i], m[4 * i + j]);
}

/* det[[x y z]] of rows a < b < c (3 limbs), by expansion along z:
 * z_a·m(b,c) − z_b·m(a,c) + z_c·m(a,b). Each minor m (|m| < 2^125) is split as
 * mh·2^63 + ml with 0 <= ml < 2^63, |mh| < 2^62: the three products z·mh (< 2^124 each)
 * and z·ml (< 2^125) sum in 128 bits to A and B, and det = A·2^63 + B. */
static void fx_det3(const int64_t *z, limb m2[16][2], int a, int b, int c, limb r[3])
{
    const limb *m[3];
    int64_t zz[3];
    fx128 A, B;
    limb k = 0;
    int t;
    zz[0] = z[a], zz[1] = -z[b], zz[2] = z[c];
    m[0] = m2[4 * b + c], m[1] = m2[4 * a + c], m[2] = m2[4 * a + b];
    A.lo = A.hi = B.lo = B.hi = 0;
    for (t = 0; t < 3; t++) {
        int64_t mh = fx_s64(m[t][1] << 1 | m[t][0] >> 63);
        int64_t ml = (int64_t)(m[t][0] & 0x7FFFFFFFFFFFFFFFu);
        A = fx_add128(A, fx_mul64(zz[t], mh));
        B = fx_add128(B, fx_mul64(zz[t], ml));
    }
    r[0] = A.lo << 63;
    r[1] = A.lo >> 1 | A.hi << 63;
    r[2] = A.hi >> 1 | (A.hi & 0x8000000000000000u); /* arithmetic shift */
    r[0] = svam__limb_adc(r[0], B.lo, &k);
    r[1] = svam__limb_adc(r[1], B.hi, &k);
    r[2] = svam__limb_adc(r[2], svam__limb_neg_mask(B.hi), &k);
}

double svam__fixed_scale(double maxabs)
{
    int e;
    double f;
    if (!(maxabs > 0.0) || maxabs > 1e300)
        return 0.0;
    f = frexp(maxabs, &e); /* maxabs = f·2^e, 0.5 <= f < 1 */
    if (f == 0.5)
        e--; /* maxabs = 2^e itself may map to 2^61 */
    if (61 - e > 1000 || 61 - e < -1000)
        return 0.0;
    return ldexp(1.0, 61 - e);
}

int svam__to_fixed(double x, double scale, int64_t *X)
{
    double y = x * scale;
    int64_t i;
    if (!(fabs(y) <= 2305843009213693952.0)) /* 2^61; also rejects NaN */
        return 0;
    i = (int64_t)y;
    /* a power-of-two scaling is exact unless it underflows, which leaves no integer but 0 */
    if ((double)i != y || (i == 0 && x != 0.0))
        return 0;
    *X = i;
    return 1;
}

int svam__orient3d_fixed(const int64_t a[3], const int64_t b[3], const int64_t c[3],
                         const int64_t d[3])
{
    const int64_t *p[3];
    int64_t x[3], y[3], z[3];
    limb m2[16][2], r[3];
    int i;
    p[0] = a, p[1] = b, p[2] = c;
    for (i = 0; i < 3; i++) { /* |X| <= 2^61: differences are exact */
        x[i] = p[i][0] - d[0];
        y[i] = p[i][1] - d[1];
        z[i] = p[i][2] - d[2];
    }
    fx_minors2(x, y, 3, m2);
    fx_det3(z, m2, 0, 1, 2, r);
    return -svam__limbs_sign(r, 3); /* public orient3d = −det[a−d; b−d; c−d] */
}

/* The public insphere sign of X[0..4]; cof[k] receives the sign of the public
 * orient3d of the four points other than X[k] (in order). */
static int insphere_fixed(const int64_t *const X[5], int cof[5])
{
    int64_t d[4][3], x[4], y[4], z[4];
    limb m2[16][2], M[4][3], L[2], det[5], S[3], t[5];
    int i, k;
    for (i = 0; i < 4; i++) {
        for (k = 0; k < 3; k++)
            d[i][k] = X[i][k] - X[4][k];
        x[i] = d[i][0], y[i] = d[i][1], z[i] = d[i][2];
    }
    fx_minors2(x, y, 4, m2);
    fx_det3(z, m2, 1, 2, 3, M[0]);
    fx_det3(z, m2, 0, 2, 3, M[1]);
    fx_det3(z, m2, 0, 1, 3, M[2]);
    fx_det3(z, m2, 0, 1, 2, M[3]);
    /* Shewchuk's det[Δ_i, L_i] = −L0·M0 + L1·M1 − L2·M2 + L3·M3 along the lifted column;
     * the public insphere is its negative. det[Δ_i, 1] = −M0 + M1 − M2 + M3 likewise. */
    for (i = 0; i < 5; i++)
        det[i] = 0;
    S[0] = S[1] = S[2] = 0;
    for (i = 0; i < 4; i++) {
        fx_lift(d[i], 3, L);
        fx_mul_2xn(L, M[i], 3, t);
        if (i % 2 == 0) {
            svam__limbs_sub(det, t, 5);
            svam__limbs_sub(S, M[i], 3);
        } else {
            svam__limbs_add(det, t, 5);
            svam__limbs_add(S, M[i], 3);
        }
        cof[i] = -svam__limbs_sign(M[i], 3); /* orient3d(others of i, then X[4]) = −det[.. − X4] */
    }
    cof[4] = -svam__limbs_sign(S, 3);
    return -svam__limbs_sign(det, 5);
}

/* The public incircle sign of the 2D fixed-point points u[0..3]:
 * det[u_i − u3, |u_i − u3|²] = L0·m(1,2) − L1·m(0,2) + L2·m(0,1) < 3·2^250 (4 limbs). */
static int incircle_fixed(int64_t u[4][2])
{
    int64_t d[3][2], x[3], y[3];
    limb m2[16][2], L[2], det[4] = {0, 0, 0, 0}, t[4];
    static const int pair[3] = {4 * 1 + 2, 4 * 0 + 2, 4 * 0 + 1};
    int i;
    for (i = 0; i < 3; i++) {
        x[i] = d[i][0] = u[i][0] - u[3][0];
        y[i] = d[i][1] = u[i][1] - u[3][1];
    }
    fx_minors2(x, y, 3, m2);
    for (i = 0; i < 3; i++) {
        fx_lift(d[i], 2, L);
        fx_mul_2xn(L, m2[pair[i]], 2, t);
        if (i == 1)
            svam__limbs_sub(det, t, 4);
        else
            svam__limbs_add(det, t, 4);
    }
    return svam__limbs_sign(det, 4);
}

/* If exactly four of X[0..4] share coordinate *k, the index of the fifth; else -1. */
static int fixed_odd_one(const int64_t *const X[5], int *k)
{
    for (*k = 0; *k < 3; (*k)++) {
        int64_t a = X[0][*k], b = X[1][*k];
        int i, odd = -1, miss = 0;
        if (a != b) { /* X0 or X1 is the odd one, or neither */
            for (i = 2; i < 5 && X[i][*k] == b; i++)
                ;
            if (i == 5)
                return 0;
            for (i = 2; i < 5 && X[i][*k] == a; i++)
                ;
            if (i == 5)
                return 1;
            continue;
        }
        for (i = 2; i < 5; i++)
            if (X[i][*k] != a)
                miss++, odd = i;
        if (miss == 1)
            return odd;
    }
    return -1;
}

/* The public insphere sign when four points, all but X[odd], share coordinate k:
 * −s·(X4' − X0')_k·incircle of the four projected (as insphere_reduce, in integers). */
static int insphere_fixed_factored(const int64_t *const X[5], int odd, int k)
{
    const int64_t *q[5];
    int64_t u[4][2], h;
    int i, s;
    for (i = 0; i < 5; i++)
        q[i] = X[i];
    q[odd] = X[4], q[4] = X[odd];
    s = odd == 4 ? 1 : -1;
    for (i = 0; i < 4; i++) {
        u[i][0] = q[i][(k + 1) % 3];
        u[i][1] = q[i][(k + 2) % 3];
    }
    h = q[4][k] - q[0][k];
    return -s * ((h > 0) - (h < 0)) * incircle_fixed(u);
}

int svam__insphere_fixed_sign(const int64_t *const X[5])
{
    int cof[5];
    return insphere_fixed(X, cof);
}

/* If four of X[0..4] are the corners of a rectangle with sides along an axis (as
 * axis_rectangle: two disjoint pairs differing in coordinate k only, with the same two
 * values of it), the index of the fifth point; else -1. Their lifted determinant is 0. */
static int fixed_axis_rectangle(const int64_t *const X[5])
{
    int pa[10], pb[10], pk[10], np = 0, i, j;
    for (i = 0; i < 5; i++)
        for (j = i + 1; j < 5; j++) {
            int e0, e1, e2;
            if (X[i][0] != X[j][0] && X[i][1] != X[j][1])
                continue; /* most pairs, decided by two comparisons */
            e0 = X[i][0] != X[j][0], e1 = X[i][1] != X[j][1], e2 = X[i][2] != X[j][2];
            if (e0 + e1 + e2 == 1)
                pa[np] = i, pb[np] = j, pk[np++] = e0 ? 0 : e1 ? 1 : 2;
        }
    for (i = 0; i < np; i++)
        for (j = i + 1; j < np; j++) {
            const int64_t *a = X[pa[i]], *b = X[pb[i]], *c = X[pa[j]], *d = X[pb[j]];
            int k = pk[i];
            if (pk[j] != k || pa[j] == pa[i] || pa[j] == pb[i] || pb[j] == pa[i] ||
                pb[j] == pb[i])
                continue;
            if ((a[k] == c[k] && b[k] == d[k]) || (a[k] == d[k] && b[k] == c[k]))
                return 10 - pa[i] - pb[i] - pa[j] - pb[j]; /* 0 + 1 + 2 + 3 + 4 = 10 */
        }
    return -1;
}

/* svam_insphere_sos when the unperturbed insphere is 0 and all points but X[odd] are
 * coplanar: the orientations of the other subsets, in the order of the ids. */
static int sos_four_coplanar(const int64_t *const X[5], const uint64_t id[5], int odd)
{
    int order[5], i;
    svam__id_order(id, order);
    for (i = 0; i < 5; i++) { /* as insphere_sos_given */
        const int64_t *r[4];
        int j = order[i], m, n = 0, s;
        if (j == odd)
            continue;
        for (m = 0; m < 5; m++)
            if (m != j)
                r[n++] = X[m];
        s = svam__orient3d_fixed(r[0], r[1], r[2], r[3]);
        if (s != 0)
            return (j % 2 == 0) ? -s : s;
    }
    return 0;
}

int svam__insphere_sos_fixed(const int64_t *const X[5], const uint64_t id[5])
{
    int cof[5], order[5], i, k, odd = fixed_odd_one(X, &k), s;
    if (odd >= 0) { /* four on a plane x_k = c: a 2D determinant (box faces, caps) */
        s = insphere_fixed_factored(X, odd, k);
        return s != 0 ? s : sos_four_coplanar(X, id, odd);
    }
    odd = fixed_axis_rectangle(X); /* on two faces of a box, many of the exact zeros */
    if (odd >= 0)
        return sos_four_coplanar(X, id, odd);
    s = insphere_fixed(X, cof);
    if (s != 0)
        return s;
    svam__id_order(id, order);
    for (i = 0; i < 5; i++) { /* as insphere_sos_given */
        k = order[i];
        if (cof[k] != 0)
            return (k % 2 == 0) ? -cof[k] : cof[k];
    }
    return 0;
}
