/* tests/geom/test_predicates.c — the exact predicates against a big-integer determinant
 * oracle (random, nearly degenerate and exactly degenerate inputs), the symbolic
 * perturbation (definite, antisymmetric, and consistent enough to triangulate cospherical
 * and coplanar point sets), and the exact segment/triangle intersection tests against
 * separating-axis and cone references computed in integer arithmetic. */
#include "harness.h"
#include "svam/predicates.h"
#include "geom/predicates_internal.h"
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

/* ---- deterministic random numbers ------------------------------------------------------ */

typedef struct rng {
    uint64_t s;
} rng;

static uint64_t rng_next(rng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

/* uniform in [-1, 1) with 53 random bits */
static double rng_unit(rng *r) { return ldexp((double)(rng_next(r) >> 11), -52) - 1.0; }

static int rng_int(rng *r, int lo, int hi) { return lo + (int)(rng_next(r) % (uint64_t)(hi - lo + 1)); }

/* x moved by k ulps (k in -3..3) */
static double ulps(double x, int k)
{
    while (k > 0) {
        x = nextafter(x, HUGE_VAL);
        k--;
    }
    while (k < 0) {
        x = nextafter(x, -HUGE_VAL);
        k++;
    }
    return x;
}

static int sgn(double x) { return (x > 0) - (x < 0); }

/* ---- a small signed big integer (the oracle) ------------------------------------------- */

#define BN_MAX 100
typedef struct bn {
    int n, neg;           /* magnitude d[0..n), little-endian, no leading zero; 0 has n = 0 */
    uint32_t d[BN_MAX];
} bn;

static int bn_overflowed; /* set if a result would not fit: the oracle is then void */

static void bn_trim(bn *r)
{
    while (r->n > 0 && r->d[r->n - 1] == 0)
        r->n--;
    if (r->n == 0)
        r->neg = 0;
}

static void bn_set_u64(bn *r, uint64_t m)
{
    r->neg = 0;
    r->d[0] = (uint32_t)m;
    r->d[1] = (uint32_t)(m >> 32);
    r->n = 2;
    bn_trim(r);
}

static void bn_shl(bn *r, int sh)
{
    int limbs = sh / 32, bits = sh % 32, i;
    if (r->n == 0)
        return;
    if (r->n + limbs + 1 > BN_MAX) {
        bn_overflowed = 1;
        r->n = 0;
        return;
    }
    r->d[r->n] = 0;
    for (i = r->n; i >= 0; i--) {
        uint32_t hi = r->d[i], lo = i > 0 ? r->d[i - 1] : 0;
        r->d[i + limbs] = bits ? (hi << bits) | (lo >> (32 - bits)) : hi;
    }
    for (i = 0; i < limbs; i++)
        r->d[i] = 0;
    r->n += limbs + 1;
    bn_trim(r);
}

static int mag_cmp(const bn *a, const bn *b)
{
    int i;
    if (a->n != b->n)
        return a->n < b->n ? -1 : 1;
    for (i = a->n - 1; i >= 0; i--)
        if (a->d[i] != b->d[i])
            return a->d[i] < b->d[i] ? -1 : 1;
    return 0;
}

static void mag_add(bn *r, const bn *a, const bn *b)
{
    int i, n = a->n > b->n ? a->n : b->n;
    uint64_t carry = 0;
    if (n + 1 > BN_MAX) {
        bn_overflowed = 1;
        r->n = 0;
        return;
    }
    for (i = 0; i < n; i++) {
        uint64_t s = carry + (i < a->n ? a->d[i] : 0) + (i < b->n ? b->d[i] : 0);
        r->d[i] = (uint32_t)s;
        carry = s >> 32;
    }
    r->d[n] = (uint32_t)carry;
    r->n = n + 1;
}

static void mag_sub(bn *r, const bn *a, const bn *b) /* |a| >= |b| */
{
    int i;
    int64_t borrow = 0;
    for (i = 0; i < a->n; i++) {
        int64_t s = (int64_t)a->d[i] - (i < b->n ? b->d[i] : 0) - borrow;
        borrow = s < 0;
        r->d[i] = (uint32_t)(s + (borrow ? ((int64_t)1 << 32) : 0));
    }
    r->n = a->n;
}

static void bn_add(bn *r, const bn *a, const bn *b)
{
    bn t;
    if (a->neg == b->neg) {
        mag_add(&t, a, b);
        t.neg = a->neg;
    } else if (mag_cmp(a, b) >= 0) {
        mag_sub(&t, a, b);
        t.neg = a->neg;
    } else {
        mag_sub(&t, b, a);
        t.neg = b->neg;
    }
    bn_trim(&t);
    *r = t;
}

static void bn_sub(bn *r, const bn *a, const bn *b)
{
    bn nb = *b;
    if (nb.n)
        nb.neg = !nb.neg;
    bn_add(r, a, &nb);
}

static void bn_mul(bn *r, const bn *a, const bn *b)
{
    bn t;
    int i, j;
    if (a->n == 0 || b->n == 0) {
        r->n = 0;
        r->neg = 0;
        return;
    }
    if (a->n + b->n > BN_MAX) {
        bn_overflowed = 1;
        r->n = 0;
        r->neg = 0;
        return;
    }
    memset(t.d, 0, sizeof(uint32_t) * (size_t)(a->n + b->n));
    for (i = 0; i < a->n; i++) {
        uint64_t carry = 0;
        for (j = 0; j < b->n; j++) {
            uint64_t cur = (uint64_t)a->d[i] * b->d[j] + t.d[i + j] + carry;
            t.d[i + j] = (uint32_t)cur;
            carry = cur >> 32;
        }
        t.d[i + b->n] = (uint32_t)carry;
    }
    t.n = a->n + b->n;
    t.neg = a->neg != b->neg;
    bn_trim(&t);
    *r = t;
}

static int bn_sign(const bn *a) { return a->n == 0 ? 0 : a->neg ? -1 : 1; }

/* The exponent E = min over the nonzero values of (binary exponent − 53): every value is
 * then an integer multiple of 2^E. */
static int common_exp(const double *v, int n)
{
    int i, e, best = 0, any = 0;
    for (i = 0; i < n; i++)
        if (v[i] != 0.0) {
            frexp(v[i], &e);
            if (!any || e - 53 < best)
                best = e - 53;
            any = 1;
        }
    return best;
}

/* r = x / 2^E exactly (an integer). */
static void bn_from_double(bn *r, double x, int E)
{
    int e;
    double f;
    r->n = 0;
    r->neg = 0;
    if (x == 0.0)
        return;
    f = frexp(fabs(x), &e);
    bn_set_u64(r, (uint64_t)ldexp(f, 53));
    bn_shl(r, e - 53 - E);
    r->neg = x < 0 && r->n > 0;
}

/* det of the rows row.. of m restricted to the ncols columns cols[] (ncols = rows left),
 * by Laplace expansion along the first remaining row. */
static void bn_det(bn *r, bn m[5][5], int row, const int *cols, int ncols)
{
    int j, k;
    bn acc, t, sub;
    if (ncols == 1) {
        *r = m[row][cols[0]];
        return;
    }
    acc.n = 0;
    acc.neg = 0;
    for (j = 0; j < ncols; j++) {
        int rest[5], nr = 0;
        if (m[row][cols[j]].n == 0)
            continue;
        for (k = 0; k < ncols; k++)
            if (k != j)
                rest[nr++] = cols[k];
        bn_det(&sub, m, row + 1, rest, nr);
        bn_mul(&t, &m[row][cols[j]], &sub);
        if (j % 2)
            bn_sub(&acc, &acc, &t);
        else
            bn_add(&acc, &acc, &t);
    }
    *r = acc;
}

static int det_sign(bn m[5][5], int n)
{
    static const int cols[5] = {0, 1, 2, 3, 4};
    bn r;
    bn_det(&r, m, 0, cols, n);
    return bn_sign(&r);
}

/* Rows p_i − base (dims coordinates), optionally followed by the lifted |p_i − base|². */
static int oracle_translated(const double *const *p, int rows, const double *base, int dims,
                             int lifted)
{
    double v[40];
    bn m[5][5], b[3], x;
    int i, k, nv = 0, E;
    for (i = 0; i < rows; i++)
        for (k = 0; k < dims; k++)
            v[nv++] = p[i][k];
    for (k = 0; k < dims; k++)
        v[nv++] = base[k];
    E = common_exp(v, nv);
    for (k = 0; k < dims; k++)
        bn_from_double(&b[k], base[k], E);
    for (i = 0; i < rows; i++) {
        bn lift;
        lift.n = 0;
        lift.neg = 0;
        for (k = 0; k < dims; k++) {
            bn sq;
            bn_from_double(&x, p[i][k], E);
            bn_sub(&m[i][k], &x, &b[k]);
            bn_mul(&sq, &m[i][k], &m[i][k]);
            bn_add(&lift, &lift, &sq);
        }
        if (lifted)
            m[i][dims] = lift;
    }
    return det_sign(m, rows);
}

static int oracle_orient2d(const double *a, const double *b, const double *c)
{
    const double *p[2];
    p[0] = b, p[1] = c;
    return oracle_translated(p, 2, a, 2, 0);
}

static int oracle_orient3d(const double *a, const double *b, const double *c, const double *d)
{
    const double *p[3];
    p[0] = b, p[1] = c, p[2] = d;
    return oracle_translated(p, 3, a, 3, 0);
}

/* incircle = det[a−d, |a−d|²; b−d, ..; c−d, ..] */
static int oracle_incircle(const double *a, const double *b, const double *c, const double *d)
{
    const double *p[3];
    p[0] = a, p[1] = b, p[2] = c;
    return oracle_translated(p, 3, d, 2, 1);
}

/* svam_insphere = −det[a−e, |a−e|²; ...; d−e, ..] (Shewchuk's insphere is the det) */
static int oracle_insphere(const double *a, const double *b, const double *c, const double *d,
                           const double *e)
{
    const double *p[4];
    p[0] = a, p[1] = b, p[2] = c, p[3] = d;
    return -oracle_translated(p, 4, e, 3, 1);
}

/* The perturbed insphere from the raw 5×5 lifted determinant [x y z w+δ 1]: the
 * coefficient of δ_k is the determinant with the lifted column replaced by the k-th unit
 * vector; δ of a smaller id dominates. Returns −sign (svam's sign convention). */
static int oracle_insphere_sos(const double *const p[5], const uint64_t id[5])
{
    double v[15];
    bn m[5][5];
    int i, k, E, s, order[5], done[5] = {0, 0, 0, 0, 0};
    for (i = 0; i < 5; i++)
        for (k = 0; k < 3; k++)
            v[3 * i + k] = p[i][k];
    E = common_exp(v, 15);
    for (i = 0; i < 5; i++) {
        bn w, sq;
        w.n = 0;
        w.neg = 0;
        for (k = 0; k < 3; k++) {
            bn_from_double(&m[i][k], p[i][k], E);
            bn_mul(&sq, &m[i][k], &m[i][k]);
            bn_add(&w, &w, &sq);
        }
        m[i][3] = w;
        bn_set_u64(&m[i][4], 1);
    }
    /* columns scaled by 2^-E (x, y, z), 2^-2E (w), 1: positive factors keep the sign */
    s = det_sign(m, 5);
    if (s)
        return -s;
    for (i = 0; i < 5; i++) { /* selection by increasing id */
        int best = -1;
        for (k = 0; k < 5; k++)
            if (!done[k] && (best < 0 || id[k] < id[best]))
                best = k;
        order[i] = best;
        done[best] = 1;
    }
    for (i = 0; i < 5; i++) {
        bn mm[5][5];
        int r;
        memcpy(mm, m, sizeof mm);
        for (r = 0; r < 5; r++) {
            mm[r][3].n = 0;
            mm[r][3].neg = 0;
        }
        bn_set_u64(&mm[order[i]][3], 1);
        s = det_sign(mm, 5);
        if (s)
            return -s;
    }
    return 0;
}

/* ---- comparing the predicates with the oracle ------------------------------------------ */

typedef struct tally {
    long n, bad, void_oracle;
    char first[200];
} tally;

static void tally_init(tally *t)
{
    t->n = t->bad = t->void_oracle = 0;
    t->first[0] = '\0';
}

static void tally_add(tally *t, int got, int want, const char *what)
{
    t->n++;
    if (bn_overflowed) {
        t->void_oracle++;
        bn_overflowed = 0;
        return;
    }
    if (got != want) {
        if (t->bad == 0)
            snprintf(t->first, sizeof t->first, "%s: got %d, exact %d", what, got, want);
        t->bad++;
    }
}

#define CHECK_TALLY(t)                                                                           \
    CHECK_MSG((t).bad == 0 && (t).void_oracle == 0 && (t).n > 0,                                 \
              "%ld of %ld disagree with the oracle (%ld void); first: %s", (t).bad, (t).n,       \
              (t).void_oracle, (t).first)

static void check_o2(tally *t, const double *a, const double *b, const double *c)
{
    tally_add(t, sgn(svam_orient2d(a, b, c)), oracle_orient2d(a, b, c), "orient2d");
}

static void check_o3(tally *t, const double *a, const double *b, const double *c, const double *d)
{
    tally_add(t, sgn(svam_orient3d(a, b, c, d)), oracle_orient3d(a, b, c, d), "orient3d");
}

static void check_ic(tally *t, const double *a, const double *b, const double *c, const double *d)
{
    tally_add(t, sgn(svam_incircle(a, b, c, d)), oracle_incircle(a, b, c, d), "incircle");
}

static void check_is(tally *t, const double *a, const double *b, const double *c, const double *d,
                     const double *e)
{
    tally_add(t, sgn(svam_insphere(a, b, c, d, e)), oracle_insphere(a, b, c, d, e), "insphere");
}

static void rand_point(rng *r, double *p, int dims, double scale)
{
    int k;
    for (k = 0; k < dims; k++)
        p[k] = scale * rng_unit(r);
}

/* ---- sign conventions ------------------------------------------------------------------ */

TEST(predicates_sign_conventions_match_the_header_on_textbook_cases)
{
    double o[3] = {0, 0, 0}, x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};
    double in3[3] = {0.25, 0.25, 0.25}, out3[3] = {2, 2, 2};
    double a[2] = {1, 0}, b[2] = {0, 1}, c[2] = {-1, 0}, in2[2] = {0, 0}, out2[2] = {3, 3};
    double on2[2] = {0, -1};
    /* the unit tet (o, x, y, z) has volume +1/6: orient3d = 1, normal x × y = z points at z */
    CHECK(svam_orient3d(o, x, y, z) == 1.0);
    CHECK(svam_orient3d(o, y, x, z) == -1.0);
    CHECK(oracle_orient3d(o, x, y, z) == 1);
    CHECK(svam_orient2d(a, b, c) > 0 && oracle_orient2d(a, b, c) == 1);
    CHECK(svam_orient2d(a, c, b) < 0);
    CHECK(svam_incircle(a, b, c, in2) > 0 && oracle_incircle(a, b, c, in2) == 1);
    CHECK(svam_incircle(a, b, c, out2) < 0);
    CHECK(svam_incircle(a, b, c, on2) == 0.0);
    CHECK(svam_incircle(a, c, b, in2) < 0);
    CHECK(svam_insphere(o, x, y, z, in3) > 0 && oracle_insphere(o, x, y, z, in3) == 1);
    CHECK(svam_insphere(o, x, y, z, out3) < 0 && oracle_insphere(o, x, y, z, out3) == -1);
    CHECK(svam_insphere(o, y, x, z, in3) < 0);
    {
        double on[3] = {1, 1, 1}; /* the 8th cube corner is on the sphere of the unit tet */
        CHECK(svam_insphere(o, x, y, z, on) == 0.0);
        CHECK(svam_insphere_sign(o, x, y, z, on) == 0);
        CHECK(svam_orient3d_sign(o, x, y, on) == 1);
    }
}

/* ---- random inputs ----------------------------------------------------------------------- */

TEST(predicates_orient_signs_match_bigint_on_random_inputs)
{
    rng r = {1};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 100000; i++) {
        double p[4][3], s = ldexp(1.0, rng_int(&r, -30, 30));
        int k;
        for (k = 0; k < 4; k++)
            rand_point(&r, p[k], 3, s);
        check_o2(&t, p[0], p[1], p[2]);
        check_o3(&t, p[0], p[1], p[2], p[3]);
    }
    CHECK_TALLY(t);
}

TEST(predicates_incircle_insphere_signs_match_bigint_on_random_inputs)
{
    rng r = {2};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 60000; i++) {
        double p[5][3], s = ldexp(1.0, rng_int(&r, -30, 30));
        int k;
        for (k = 0; k < 5; k++)
            rand_point(&r, p[k], 3, s);
        check_ic(&t, p[0], p[1], p[2], p[3]);
        check_is(&t, p[0], p[1], p[2], p[3], p[4]);
    }
    CHECK_TALLY(t);
}

/* ---- nearly degenerate inputs: points on a line / plane / circle / sphere, rounded and
 * moved by a few ulps; the filters fail and the exact stages decide ----------------------- */

TEST(predicates_orient_signs_match_bigint_near_lines_and_planes)
{
    rng r = {3};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 150000; i++) {
        double a[3], b[3], c[3], d[3], u = rng_unit(&r) * 2, v = rng_unit(&r) * 2;
        double off = (i % 3 == 0) ? 0.0 : ldexp(rng_unit(&r), rng_int(&r, 0, 20));
        int k;
        for (k = 0; k < 3; k++) {
            a[k] = off + rng_unit(&r);
            b[k] = off + rng_unit(&r);
            c[k] = off + rng_unit(&r);
        }
        for (k = 0; k < 3; k++) {
            double l = a[k] + u * (b[k] - a[k]);
            double pl = a[k] + u * (b[k] - a[k]) + v * (c[k] - a[k]);
            d[k] = ulps(pl, rng_int(&r, -2, 2));
            c[k] = (i % 2) ? ulps(l, rng_int(&r, -2, 2)) : c[k];
        }
        check_o2(&t, a, b, c);
        check_o3(&t, a, b, c, d);
    }
    CHECK_TALLY(t);
}

TEST(predicates_incircle_insphere_signs_match_bigint_near_circles_and_spheres)
{
    rng r = {4};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 40000; i++) {
        double p[5][3], ctr[3], rad = ldexp(1.0 + rng_unit(&r) * 0.5, rng_int(&r, -8, 8));
        int k, j;
        for (k = 0; k < 3; k++)
            ctr[k] = (i % 2) ? ldexp(rng_unit(&r), rng_int(&r, 0, 12)) : rng_unit(&r);
        for (j = 0; j < 5; j++) {
            double th = 3.2 * rng_unit(&r), ph = 1.6 * rng_unit(&r);
            double dir[3];
            dir[0] = cos(th) * cos(ph), dir[1] = sin(th) * cos(ph), dir[2] = sin(ph);
            for (k = 0; k < 3; k++)
                p[j][k] = ulps(ctr[k] + rad * dir[k], rng_int(&r, -2, 2));
        }
        /* the 2D case uses the circle z = const: recompute with ph = 0 for the first four */
        {
            double q[4][2];
            for (j = 0; j < 4; j++) {
                double th = 3.2 * rng_unit(&r);
                q[j][0] = ulps(ctr[0] + rad * cos(th), rng_int(&r, -1, 1));
                q[j][1] = ulps(ctr[1] + rad * sin(th), rng_int(&r, -1, 1));
            }
            check_ic(&t, q[0], q[1], q[2], q[3]);
        }
        check_is(&t, p[0], p[1], p[2], p[3], p[4]);
    }
    CHECK_TALLY(t);
}

/* ---- exactly degenerate inputs ------------------------------------------------------------ */

/* All 48 signed permutations of (x, y, z) lie exactly on the sphere |p| = |(x, y, z)|;
 * their differences are generally NOT exact, which forces the exact fall-back. */
static void signed_perm(const double v[3], int code, double out[3])
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int k;
    for (k = 0; k < 3; k++)
        out[k] = ((code >> (k + 3)) & 1 ? -1.0 : 1.0) * v[perm[code % 6][k]];
}

TEST(predicates_exact_zero_on_cospherical_and_coplanar_points_with_inexact_differences)
{
    rng r = {5};
    tally t;
    int i;
    long zeros = 0;
    tally_init(&t);
    for (i = 0; i < 25000; i++) {
        double v[3], p[5][3], q[4][2];
        int j, k;
        for (k = 0; k < 3; k++)
            v[k] = ldexp(rng_unit(&r), rng_int(&r, -3, 3));
        for (j = 0; j < 5; j++)
            signed_perm(v, rng_int(&r, 0, 47), p[j]);
        for (j = 0; j < 4; j++) { /* (±x, ±y), (±y, ±x): on one circle */
            int sw = rng_int(&r, 0, 1);
            q[j][0] = (rng_int(&r, 0, 1) ? -1 : 1) * v[sw];
            q[j][1] = (rng_int(&r, 0, 1) ? -1 : 1) * v[1 - sw];
        }
        check_is(&t, p[0], p[1], p[2], p[3], p[4]);
        check_ic(&t, q[0], q[1], q[2], q[3]);
        zeros += svam_insphere(p[0], p[1], p[2], p[3], p[4]) == 0.0;
        /* the plane z = x (exact) with coordinates of mixed magnitudes */
        for (j = 0; j < 4; j++) {
            p[j][0] = ldexp(rng_unit(&r), rng_int(&r, -20, 20));
            p[j][1] = ldexp(rng_unit(&r), rng_int(&r, -20, 20));
            p[j][2] = p[j][0];
        }
        check_o3(&t, p[0], p[1], p[2], p[3]);
        /* the line y = x in 2D */
        for (j = 0; j < 3; j++)
            q[j][0] = q[j][1] = ldexp(rng_unit(&r), rng_int(&r, -20, 20));
        check_o2(&t, q[0], q[1], q[2]);
        zeros += svam_orient2d(q[0], q[1], q[2]) == 0.0;
    }
    CHECK_TALLY(t);
    CHECK(zeros > 25000); /* the degenerate cases really were degenerate */
}

TEST(predicates_signs_match_bigint_on_integer_grids_and_lattice_spheres)
{
    /* grid points (many collinear / coplanar / cocircular / cospherical subsets), scaled by
     * 2^-3 and translated by a dyadic offset so that differences stay exact */
    double sph[200][3];
    int ns = 0, x, y, z, i;
    rng r = {6};
    tally t;
    tally_init(&t);
    for (x = -5; x <= 5; x++)
        for (y = -5; y <= 5; y++)
            for (z = -5; z <= 5; z++)
                if (x * x + y * y + z * z == 25 || x * x + y * y + z * z == 9) {
                    if (ns < 200) {
                        sph[ns][0] = x, sph[ns][1] = y, sph[ns][2] = z;
                        ns++;
                    }
                }
    for (i = 0; i < 70000; i++) {
        double p[5][3], off = (i % 2) ? 1024.5 : -3.25, sc = ldexp(1.0, -3);
        int j, k;
        for (j = 0; j < 5; j++) {
            if (i % 3 == 0) {
                const double *s = sph[rng_int(&r, 0, ns - 1)];
                for (k = 0; k < 3; k++)
                    p[j][k] = s[k] * sc + off;
            } else {
                for (k = 0; k < 3; k++)
                    p[j][k] = rng_int(&r, -2, 2) * sc + off;
            }
        }
        check_o2(&t, p[0], p[1], p[2]);
        check_o3(&t, p[0], p[1], p[2], p[3]);
        check_ic(&t, p[0], p[1], p[2], p[3]);
        check_is(&t, p[0], p[1], p[2], p[3], p[4]);
    }
    CHECK_TALLY(t);
}

TEST(predicates_signs_match_bigint_at_extreme_magnitudes)
{
    rng r = {7};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 20000; i++) {
        double p[5][3], s = ldexp(1.0, (i % 2) ? 90 : -90);
        int j, k;
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++)
                p[j][k] = s * ((i % 4 < 2) ? rng_unit(&r) : (double)rng_int(&r, -2, 2));
        check_o2(&t, p[0], p[1], p[2]);
        check_o3(&t, p[0], p[1], p[2], p[3]);
        check_ic(&t, p[0], p[1], p[2], p[3]);
        check_is(&t, p[0], p[1], p[2], p[3], p[4]);
    }
    CHECK_TALLY(t);
}

TEST(predicates_antisymmetric_under_swaps_and_invariant_under_exact_translation)
{
    rng r = {8};
    long bad = 0;
    int i;
    for (i = 0; i < 20000; i++) {
        double p[5][3], q[5][3], off = ldexp(1.0, rng_int(&r, 0, 30));
        int j, k, s;
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++) {
                p[j][k] = rng_int(&r, -3, 3) + ((i % 2) ? rng_unit(&r) * 1e-3 : 0.0);
                q[j][k] = p[j][k] + off; /* exact only for grid points: checked below */
            }
        s = svam_orient3d_sign(p[0], p[1], p[2], p[3]);
        bad += svam_orient3d_sign(p[1], p[0], p[2], p[3]) != -s;
        bad += svam_orient3d_sign(p[0], p[1], p[3], p[2]) != -s;
        bad += svam_orient3d_sign(p[1], p[2], p[3], p[0]) != -s;
        s = svam_insphere_sign(p[0], p[1], p[2], p[3], p[4]);
        bad += svam_insphere_sign(p[1], p[0], p[2], p[3], p[4]) != -s;
        bad += svam_insphere_sign(p[0], p[1], p[2], p[4], p[3]) != -s;
        bad += svam_insphere_sign(p[4], p[0], p[1], p[2], p[3]) != s;
        s = svam_incircle_sign(p[0], p[1], p[2], p[3]);
        bad += svam_incircle_sign(p[0], p[1], p[3], p[2]) != -s;
        bad += svam_incircle_sign(p[3], p[0], p[1], p[2]) != -s;
        if (i % 2 == 0) {
            bad += svam_orient3d_sign(q[0], q[1], q[2], q[3]) !=
                   svam_orient3d_sign(p[0], p[1], p[2], p[3]);
            bad += svam_insphere_sign(q[0], q[1], q[2], q[3], q[4]) !=
                   svam_insphere_sign(p[0], p[1], p[2], p[3], p[4]);
        }
    }
    CHECK_MSG(bad == 0, "%ld violations", bad);
}

/* ---- FMA contraction ----------------------------------------------------------------------
 * Veltkamp's split must give two halves of at most 26 significant bits; if the compiler
 * contracts `c − a` (c = (2^27+1)·a) into a fused multiply-add, hi = a and lo = 0, and
 * the expansion arithmetic built on it is no longer what Shewchuk's proofs are about.
 * Checked on predicates.c's own split (the library's compilation) and on a copy compiled
 * here (the project-wide flags). */

/* number of significant bits of x (0 for 0) */
static int sig_bits(double x)
{
    int e, n = 0;
    double f;
    if (x == 0.0)
        return 0;
    f = frexp(fabs(x), &e);
    while (f != floor(f)) {
        f *= 2.0;
        n++;
    }
    while (f >= 2.0 && fmod(f, 2.0) == 0.0)
        f /= 2.0, n--;
    return n;
}

static int split_ok(double a, double hi, double lo)
{
    return hi + lo == a && sig_bits(hi) <= 26 && sig_bits(lo) <= 26;
}

static void local_split(double a, double *hi, double *lo)
{
    double c = 134217729.0 * a, big = c - a;
    *hi = c - big;
    *lo = a - *hi;
}

/* x + y == a·b exactly, by the oracle */
static int product_exact(double a, double b, double x, double y)
{
    double v[2], w[2];
    bn A, B, P, X, Y, S;
    int E, F;
    v[0] = a, v[1] = b;
    E = common_exp(v, 2);
    w[0] = x, w[1] = y;
    F = common_exp(w, 2);
    F = F < 2 * E ? F : 2 * E; /* every value below is a multiple of 2^F */
    bn_from_double(&A, a, E);
    bn_from_double(&B, b, E);
    bn_mul(&P, &A, &B); /* a·b / 2^(2E) */
    bn_shl(&P, 2 * E - F);
    bn_from_double(&X, x, F);
    bn_from_double(&Y, y, F);
    bn_add(&S, &X, &Y);
    bn_sub(&S, &S, &P);
    return bn_sign(&S) == 0 && !bn_overflowed;
}

TEST(predicates_split_and_product_are_exact_and_fail_if_fma_contracted)
{
    rng r = {19};
    long bad_lib = 0, bad_local = 0, bad_prod = 0;
    int i;
    for (i = 0; i < 100000; i++) {
        double a = ldexp(rng_unit(&r), rng_int(&r, -60, 60));
        double b = ldexp(rng_unit(&r), rng_int(&r, -60, 60)), hi, lo, x, y;
        svam__veltkamp_split(a, &hi, &lo);
        bad_lib += !split_ok(a, hi, lo);
        local_split(a, &hi, &lo);
        bad_local += !split_ok(a, hi, lo);
        svam__two_product(a, b, &x, &y);
        bad_prod += !product_exact(a, b, x, y) || x != a * b;
    }
    CHECK_MSG(bad_lib == 0, "%ld bad splits in predicates.c: compiled with FMA contraction?",
              bad_lib);
    CHECK_MSG(bad_local == 0, "%ld bad splits here: project compiled with FMA contraction?",
              bad_local);
    CHECK_MSG(bad_prod == 0, "%ld inexact Dekker products", bad_prod);
}

/* p·s − q·r = ±1 with 53-bit integers: the products need all 106 bits, so the sign is
 * decided by the low halves of the exact products (the stage-B expansion). */

/* x·p + y·q = g = gcd(p, q) (|x| <= q, |y| <= p) */
static int64_t ext_gcd(int64_t p, int64_t q, int64_t *x, int64_t *y)
{
    int64_t x0 = 1, y0 = 0, x1 = 0, y1 = 1;
    while (q != 0) {
        int64_t t = p / q, tmp;
        tmp = p - t * q, p = q, q = tmp;
        tmp = x0 - t * x1, x0 = x1, x1 = tmp;
        tmp = y0 - t * y1, y0 = y1, y1 = tmp;
    }
    *x = x0;
    *y = y0;
    return p;
}

TEST(predicates_signs_exact_when_products_need_all_106_bits)
{
    rng r = {9};
    tally t;
    long n = 0;
    tally_init(&t);
    while (n < 20000) {
        int64_t p = (int64_t)(rng_next(&r) >> 11) | ((int64_t)1 << 52);
        int64_t q = (int64_t)(rng_next(&r) >> 11) | ((int64_t)1 << 52), x, y;
        double a[3], b[3], c[3] = {0, 0, 0}, d[3] = {0, 0, 1}, sg = (n % 2) ? 1.0 : -1.0;
        if (ext_gcd(p, q, &x, &y) != 1)
            continue;
        /* a = (p, q), b = (−y, x)·sg: det[a; b] = sg·(p·x + q·y) = sg */
        a[0] = (double)p, a[1] = (double)q, a[2] = 0;
        b[0] = sg * (double)(-y), b[1] = sg * (double)x, b[2] = 0;
        CHECK(svam_orient2d_sign(c, a, b) == (int)sg); /* det[a − c; b − c] */
        check_o2(&t, c, a, b);
        check_o3(&t, c, a, b, d);
        n++;
    }
    CHECK_TALLY(t);
}

/* ---- shared coordinates: the exact factorisations of predicates.c --------------------
 * Coordinates drawn from two values per axis (or fresh), of mixed magnitudes so that the
 * differences are inexact: points in planes parallel to a coordinate plane, pairs that
 * differ in one coordinate only, and rectangles in all positions of the argument lists. */

static double mixed(rng *r) { return ldexp(rng_unit(r), rng_int(r, -20, 20)); }

static void shared_coordinate_points(rng *r, double p[5][3])
{
    double pool[3][2];
    int j, k;
    for (k = 0; k < 3; k++)
        pool[k][0] = mixed(r), pool[k][1] = mixed(r);
    for (j = 0; j < 5; j++)
        for (k = 0; k < 3; k++)
            p[j][k] = rng_int(r, 0, 3) ? pool[k][rng_int(r, 0, 1)] : mixed(r);
}

TEST(predicates_signs_match_bigint_when_points_share_coordinates_exactly)
{
    rng r = {21};
    tally t;
    long zeros = 0;
    int i;
    tally_init(&t);
    for (i = 0; i < 60000; i++) {
        double p[5][3];
        shared_coordinate_points(&r, p);
        check_o3(&t, p[0], p[1], p[2], p[3]);
        check_o3(&t, p[4], p[2], p[0], p[1]);
        check_ic(&t, p[0], p[1], p[2], p[3]); /* the (x, y) projections */
        check_is(&t, p[0], p[1], p[2], p[3], p[4]);
        check_is(&t, p[3], p[4], p[1], p[0], p[2]);
        zeros += svam_orient3d(p[0], p[1], p[2], p[3]) == 0.0;
        zeros += svam_insphere(p[0], p[1], p[2], p[3], p[4]) == 0.0;
    }
    CHECK_TALLY(t);
    CHECK(zeros > 20000); /* the factorisations really were exercised on exact zeros */
}

TEST(predicates_axis_rectangles_are_exactly_cocircular_and_near_rectangles_are_not)
{
    rng r = {22};
    tally t;
    long zeros = 0, nudged = 0;
    int i;
    tally_init(&t);
    for (i = 0; i < 40000; i++) {
        /* corners (u, s), (u, t), (v, s), (v, t) with s, t along axis k, in a random order */
        double q[5][3], u[3], v[3], s = mixed(&r), w = mixed(&r), *c[5];
        int k = rng_int(&r, 0, 2), j, m, perm[4] = {0, 1, 2, 3};
        for (m = 0; m < 3; m++)
            u[m] = mixed(&r), v[m] = (i % 4 == 0 && m != k) ? u[m] : mixed(&r);
        for (j = 0; j < 4; j++) {
            for (m = 0; m < 3; m++)
                q[j][m] = (j < 2) ? u[m] : v[m];
            q[j][k] = (j % 2) ? w : s;
        }
        rand_point(&r, q[4], 3, ldexp(1.0, rng_int(&r, -20, 20)));
        for (j = 3; j > 0; j--) {
            int o = rng_int(&r, 0, j), x = perm[j];
            perm[j] = perm[o], perm[o] = x;
        }
        if (i % 2) { /* one coordinate one ulp off: no longer a rectangle */
            j = rng_int(&r, 0, 3), m = rng_int(&r, 0, 2);
            q[j][m] = ulps(q[j][m], rng_int(&r, 0, 1) ? 1 : -1);
            nudged++;
        }
        for (j = 0; j < 4; j++)
            c[j] = q[perm[j]];
        c[4] = q[4];
        check_is(&t, c[0], c[1], c[2], c[3], c[4]);
        check_is(&t, c[4], c[0], c[1], c[2], c[3]);
        check_o3(&t, c[0], c[1], c[2], c[3]);
        /* in 2D: the rectangle's projection along the third axis, if k is not it */
        if (k != 2)
            check_ic(&t, c[0], c[1], c[2], c[3]);
        zeros += svam_insphere(c[0], c[1], c[2], c[3], c[4]) == 0.0;
    }
    CHECK_TALLY(t);
    CHECK(zeros >= 20000 - 100 && nudged == 20000);
}

/* Five distinct ids below 6000 (small, so that ties in the random draw are frequent). */
static void random_distinct_ids(rng *r, uint64_t id[5])
{
    int j, k;
    for (j = 0; j < 5; j++)
        id[j] = rng_next(r) % 1000;
    for (j = 1; j < 5; j++)
        for (k = 0; k < j; k++)
            if (id[k] == id[j])
                id[j] += 1000 * (uint64_t)(j + 1);
}

TEST(predicates_insphere_sos_matches_bigint_on_shared_coordinates_and_rectangles)
{
    rng r = {23};
    tally t;
    int i, want;
    long factored = 0;
    tally_init(&t);
    for (i = 0; i < 30000; i++) {
        double p[5][3];
        const double *q[5];
        uint64_t id[5];
        int j, k, s;
        shared_coordinate_points(&r, p);
        if (i % 3 == 0) { /* p0..p3 an exact rectangle along a random axis */
            int ax = rng_int(&r, 0, 2);
            for (k = 0; k < 3; k++)
                if (k != ax)
                    p[1][k] = p[0][k], p[3][k] = p[2][k];
            p[2][ax] = p[0][ax], p[3][ax] = p[1][ax];
        }
        for (j = 0; j < 5; j++)
            q[j] = p[j];
        random_distinct_ids(&r, id);
        s = svam_insphere_sos(q, id);
        want = oracle_insphere_sos(q, id);
        tally_add(&t, s, want, "insphere_sos");
        if (svam__insphere_sos_factored(q, id, &s)) { /* the Delaunay code's shortcut */
            tally_add(&t, s, want, "factored insphere_sos");
            factored++;
        }
    }
    CHECK_TALLY(t);
    CHECK(factored > 10000);
}

/* ---- the fixed-point stage (integer coordinates at a power-of-two scale) ----------------- */

/* Five points in fixed point at the scale of their largest coordinate, as the Delaunay
 * code converts them; 0 if some coordinate is not representable. */
static int to_fixed5(double p[5][3], int64_t X[5][3])
{
    double m = 0;
    int j, k;
    for (j = 0; j < 5; j++)
        for (k = 0; k < 3; k++)
            m = fabs(p[j][k]) > m ? fabs(p[j][k]) : m;
    for (j = 0; j < 5; j++)
        for (k = 0; k < 3; k++)
            if (!svam__to_fixed(p[j][k], svam__fixed_scale(m), &X[j][k]))
                return 0;
    return 1;
}

/* Grid values a/(m − 1) of a unit interval, rounded (not dyadic unless m − 1 is). */
static double grid(int a, int m) { return (double)a / (double)(m - 1); }

/* Five points of one kind: 0 a box face grid near an edge, with points mirrored between
 * the two faces (cospherical by symmetry); 1 a sphere sampled by angles; 2 a small integer
 * grid scaled and translated; 3 random mixed-magnitude coordinates within 2^8; 4 kind 0
 * moved by an ulp here and there (nearly degenerate); 5 four points of the circle
 * x² + y² = 25 in a plane z = c (rounded grid values) and one off it, in any order. */
static void fixed_case(rng *r, int kind, double p[5][3])
{
    int j, k, m = rng_int(r, 5, 1200);
    if (kind == 0 || kind == 4) {
        int a0 = rng_int(r, 0, m - 4), b0 = rng_int(r, 0, m - 4), side = rng_int(r, 0, 1);
        for (j = 0; j < 5; j++) {
            double u = grid(a0 + rng_int(r, 0, 3), m), v = grid(b0 + rng_int(r, 0, 3), m);
            int f = (j > 0 && rng_int(r, 0, 2) == 0) ? -1 : rng_int(r, 0, 1);
            if (f < 0) { /* the mirror image of an earlier point across x = y */
                int o = rng_int(r, 0, j - 1);
                p[j][0] = p[o][1], p[j][1] = p[o][0], p[j][2] = p[o][2];
                continue;
            }
            p[j][f] = side;
            p[j][1 - f] = u;
            p[j][2] = v;
        }
        if (kind == 4)
            for (j = 0; j < 5; j++)
                for (k = 0; k < 3; k++)
                    if (rng_int(r, 0, 5) == 0)
                        p[j][k] = ulps(p[j][k], rng_int(r, -1, 1));
    } else if (kind == 1) {
        int a0 = rng_int(r, 1, m - 3), b0 = rng_int(r, 0, 2 * m);
        for (j = 0; j < 5; j++) {
            double th = 3.14159265358979 * (a0 + rng_int(r, 0, 2) + 0.5) / m;
            double ph = 3.14159265358979 * (b0 + rng_int(r, 0, 2)) / m;
            p[j][0] = sin(th) * cos(ph), p[j][1] = sin(th) * sin(ph), p[j][2] = cos(th);
        }
    } else if (kind == 5) {
        static const int C[12][2] = {{3, 4}, {4, 3}, {5, 0}, {0, 5}, {-3, 4}, {-4, 3},
                                     {-5, 0}, {0, -5}, {3, -4}, {-4, -3}, {4, -3}, {-3, -4}};
        double sc = grid(1, m), c = grid(rng_int(r, 0, m - 1), m);
        int odd = rng_int(r, 0, 4), ax = rng_int(r, 0, 2);
        for (j = 0; j < 5; j++) {
            const int *w = C[rng_int(r, 0, 11)];
            p[j][(ax + 1) % 3] = 0.5 + w[0] * sc, p[j][(ax + 2) % 3] = 0.5 + w[1] * sc;
            p[j][ax] = j == odd ? grid(rng_int(r, 0, m - 1), m) : c;
        }
    } else if (kind == 2) {
        double sc = ldexp(1.0, rng_int(r, -30, 30)), off = rng_int(r, -1000, 1000) * sc;
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++)
                p[j][k] = rng_int(r, -2, 2) * sc + off;
    } else {
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++)
                p[j][k] = ldexp(rng_unit(r), rng_int(r, 0, 8));
    }
}

/* The fixed-point predicates of p (images X) against the oracle, with random ids;
 * returns 1 if the insphere is exactly 0. */
static int check_fixed5(tally *t, rng *r, double p[5][3], int64_t X[5][3])
{
    const int64_t *x[5];
    const double *q[5];
    uint64_t id[5];
    int j, want = oracle_insphere(p[0], p[1], p[2], p[3], p[4]);
    for (j = 0; j < 5; j++)
        x[j] = X[j], q[j] = p[j];
    random_distinct_ids(r, id);
    tally_add(t, svam__insphere_fixed_sign(x), want, "fixed insphere");
    tally_add(t, svam__orient3d_fixed(X[0], X[1], X[2], X[3]),
              oracle_orient3d(p[0], p[1], p[2], p[3]), "fixed orient3d");
    tally_add(t, svam__orient3d_fixed(X[4], X[2], X[0], X[1]),
              oracle_orient3d(p[4], p[2], p[0], p[1]), "fixed orient3d");
    tally_add(t, svam__insphere_sos_fixed(x, id), oracle_insphere_sos(q, id),
              "fixed insphere_sos");
    return want == 0;
}

TEST(predicates_fixed_point_signs_match_bigint_on_grids_box_faces_and_spheres)
{
    rng r = {31};
    tally t;
    long converted = 0, zeros = 0, i;
    tally_init(&t);
    for (i = 0; i < 100000; i++) {
        double p[5][3];
        int64_t X[5][3];
        fixed_case(&r, (int)(i % 6), p);
        if (!to_fixed5(p, X))
            continue;
        converted++;
        zeros += check_fixed5(&t, &r, p, X);
    }
    CHECK_TALLY(t);
    CHECK(converted > 90000);
    CHECK(zeros > 10000); /* exact zeros (mirrored box faces, grids) were exercised */
}

TEST(predicates_fixed_point_signs_match_bigint_at_the_full_62_bit_range)
{
    /* coordinates ±2^61 and their neighbours at the scale 1: differences up to 2^62 and
     * determinants near the bounds the limb widths were chosen for */
    static const double top = 2305843009213693952.0; /* 2^61 */
    rng r = {32};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 20000; i++) {
        double p[5][3];
        int64_t X[5][3];
        int j, k;
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++) {
                int c = rng_int(&r, 0, 3);
                double v = c == 0 ? top : c == 1 ? top - 256.0 * rng_int(&r, 0, 3)
                                        : c == 2 ? (double)rng_int(&r, -4, 4)
                                                 : ldexp(rng_unit(&r), 61);
                p[j][k] = rng_int(&r, 0, 1) ? -v : v;
            }
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++)
                CHECK(svam__to_fixed(p[j][k], 1.0, &X[j][k]));
        check_fixed5(&t, &r, p, X);
    }
    CHECK_TALLY(t);
}

TEST(predicates_fixed_point_conversion_is_exact_or_refused)
{
    int64_t X = 7;
    double s = svam__fixed_scale(1.0);
    CHECK(s == ldexp(1.0, 61)); /* 1 itself maps to 2^61 */
    CHECK(svam__fixed_scale(0.75) == ldexp(1.0, 61));
    CHECK(svam__fixed_scale(3.0) == ldexp(1.0, 59));
    CHECK(svam__fixed_scale(0.0) == 0.0 && svam__fixed_scale(HUGE_VAL) == 0.0);
    CHECK(svam__to_fixed(1.0, s, &X) && X == (int64_t)1 << 61);
    CHECK(svam__to_fixed(-1.0 / 3.0, s, &X) && (double)X == -ldexp(1.0 / 3.0, 61));
    CHECK(svam__to_fixed(1.0 / 407.0, s, &X)); /* its last bit is 2^-61 */
    X = 7;
    CHECK(!svam__to_fixed(1.0 / 1024.0 / 3.0, s, &X) && X == 7); /* bits below 2^-61 */
    CHECK(!svam__to_fixed(2.0, s, &X));                            /* beyond 2^61 */
    CHECK(!svam__to_fixed(ldexp(1.0, -1074), 0.5, &X));            /* underflows to 0 */
    CHECK(svam__to_fixed(0.0, s, &X) && X == 0);
    CHECK(svam__to_fixed(-0.0, s, &X) && X == 0);
}

TEST(predicates_limb_products_equal_the_portable_forms_and_bigint)
{
    rng r = {33};
    int i;
    for (i = 0; i < 200000; i++) {
        static const uint64_t edge[6] = {0, 1, 0xFFFFFFFFu, 0x100000000ull, ~0ull, ~0ull - 1};
        uint64_t a = i < 36 ? edge[i % 6] : rng_next(&r), b = i < 36 ? edge[i / 6] : rng_next(&r);
        uint64_t hi, lo, hi2, lo2;
        bn x, y, z;
        if (i >= 36 && i % 3 == 0)
            a >>= rng_int(&r, 0, 63);
        svam__mul_limb(a, b, &hi, &lo);
        svam__mul_limb_halves(a, b, &hi2, &lo2);
        bn_set_u64(&x, a);
        bn_set_u64(&y, b);
        bn_mul(&z, &x, &y);
        while (z.n < 4)
            z.d[z.n++] = 0;
        CHECK(hi == hi2 && lo == lo2);
        CHECK(lo == ((uint64_t)z.d[1] << 32 | z.d[0]) && hi == ((uint64_t)z.d[3] << 32 | z.d[2]));
        if (hi != hi2 || lo != lo2)
            break;
        { /* signed: |a'|·|b'| negated when the signs differ, for a', b' below 2^63 */
            int64_t sa = (int64_t)(a >> 1) * (i % 2 ? -1 : 1);
            int64_t sb = (int64_t)(b >> 1) * (i % 4 < 2 ? 1 : -1);
            uint64_t eh, el;
            svam__mul_limb(a >> 1, b >> 1, &eh, &el);
            if ((sa < 0) != (sb < 0) && (eh | el)) { /* two's complement negation */
                el = ~el + 1;
                eh = ~eh + (el == 0);
            }
            svam__mul_s64(sa, sb, &hi, &lo);
            svam__mul_s64_portable(sa, sb, &hi2, &lo2);
            CHECK(hi == eh && lo == el && hi2 == eh && lo2 == el);
        }
    }
}

/* ---- symbolic perturbation ---------------------------------------------------------------- */

static int sos5(const double (*pts)[3], const int idx[5], const uint64_t *ids)
{
    const double *p[5];
    uint64_t id[5];
    int k;
    for (k = 0; k < 5; k++) {
        p[k] = pts[idx[k]];
        id[k] = ids[idx[k]];
    }
    return svam_insphere_sos(p, id);
}

TEST(predicates_insphere_sos_matches_the_perturbed_bigint_determinant)
{
    rng r = {10};
    tally t;
    int i;
    tally_init(&t);
    for (i = 0; i < 30000; i++) {
        double pts[5][3];
        const double *p[5];
        uint64_t id[5];
        int j, k, s;
        for (j = 0; j < 5; j++) {
            for (k = 0; k < 3; k++)
                pts[j][k] = (i % 5 == 0) ? rng_unit(&r) : (double)rng_int(&r, -1, 1);
            p[j] = pts[j];
        }
        random_distinct_ids(&r, id);
        s = svam_insphere_sos(p, id);
        tally_add(&t, s, oracle_insphere_sos(p, id), "insphere_sos");
        if (svam_insphere_sign(p[0], p[1], p[2], p[3], p[4]) != 0)
            tally_add(&t, svam_insphere_sign(p[0], p[1], p[2], p[3], p[4]), s, "sos vs exact");
    }
    CHECK_TALLY(t);
}

TEST(predicates_insphere_sos_is_definite_and_antisymmetric_on_cospherical_points)
{
    /* cube corners scaled and shifted (exact), and lattice points of the sphere |p|² = 25 */
    double pts[40][3];
    uint64_t ids[40];
    int n = 0, x, y, z, i, perm[5], bad = 0, zeros = 0, tested = 0;
    rng r = {11};
    for (x = -5; x <= 5; x++)
        for (y = -5; y <= 5; y++)
            for (z = -5; z <= 5; z++)
                if (x * x + y * y + z * z == 25) {
                    pts[n][0] = x, pts[n][1] = y, pts[n][2] = z;
                    n++;
                }
    for (i = 0; i < n; i++)
        ids[i] = (uint64_t)((i * 7919) % 101);
    for (i = 0; i < 3000; i++) {
        int idx[5], j, k, s, p;
        for (j = 0; j < 5; j++) {
            idx[j] = rng_int(&r, 0, n - 1);
            for (k = 0; k < j; k++)
                if (idx[k] == idx[j])
                    break;
            if (k < j)
                j--;
        }
        {
            const double *q[4];
            q[0] = pts[idx[0]], q[1] = pts[idx[1]], q[2] = pts[idx[2]], q[3] = pts[idx[3]];
            if (svam_orient3d_sign(q[0], q[1], q[2], q[3]) == 0)
                continue;
        }
        s = sos5((const double(*)[3])pts, idx, ids);
        zeros += s == 0;
        tested++;
        /* all 120 permutations: the sign follows the permutation's parity */
        for (p = 0; p < 120; p++) {
            int rest[5] = {0, 1, 2, 3, 4}, code = p, parity = 0, m, q2[5];
            for (m = 0; m < 5; m++) {
                int f = code % (5 - m), u;
                code /= 5 - m;
                perm[m] = rest[f];
                parity += f;
                for (u = f; u < 4 - m; u++)
                    rest[u] = rest[u + 1];
            }
            for (m = 0; m < 5; m++)
                q2[m] = idx[perm[m]];
            bad += sos5((const double(*)[3])pts, q2, ids) != ((parity % 2) ? -s : s);
        }
    }
    CHECK(n == 30);
    CHECK(tested > 1000);
    CHECK_MSG(zeros == 0, "%d zero answers", zeros);
    CHECK_MSG(bad == 0, "%d permutations with the wrong sign", bad);
}

/* Brute-force Delaunay under the perturbation: every non-flat 4-subset (positively
 * ordered) none of whose other points conflicts with it. Checks that the tets form a
 * triangulation of the hull: every face is shared by two tets with opposite
 * orientations or is on the hull (no point beyond it), and 6·Σ volume = want6vol. */
static void check_sos_triangulation(const double (*pts)[3], const uint64_t *ids, int n,
                                    double want6vol)
{
    enum { MAXF = 20000 };
    static int fkey[MAXF][3];
    static int fcount[MAXF], fsign[MAXF], fopp[MAXF];
    int nf = 0, a, b, c, d, e, ntets = 0, bad_faces = 0, fi;
    double vol6 = 0;
    for (a = 0; a < n; a++)
        for (b = a + 1; b < n; b++)
            for (c = b + 1; c < n; c++)
                for (d = c + 1; d < n; d++) {
                    int t[4], o = svam_orient3d_sign(pts[a], pts[b], pts[c], pts[d]), ok = 1, f;
                    if (o == 0)
                        continue;
                    t[0] = a, t[1] = b, t[2] = o > 0 ? c : d, t[3] = o > 0 ? d : c;
                    for (e = 0; e < n && ok; e++) {
                        int idx[5];
                        if (e == a || e == b || e == c || e == d)
                            continue;
                        idx[0] = t[0], idx[1] = t[1], idx[2] = t[2], idx[3] = t[3], idx[4] = e;
                        ok = sos5(pts, idx, ids) < 0;
                    }
                    if (!ok)
                        continue;
                    ntets++;
                    vol6 += svam_orient3d(pts[t[0]], pts[t[1]], pts[t[2]], pts[t[3]]);
                    for (f = 0; f < 4; f++) { /* face opposite t[f], sorted, with its side */
                        int v[3], m = 0, s, k, sw, tmp;
                        for (k = 0; k < 4; k++)
                            if (k != f)
                                v[m++] = t[k];
                        s = svam_orient3d_sign(pts[v[0]], pts[v[1]], pts[v[2]], pts[t[f]]);
                        for (sw = 0; sw < 3; sw++)
                            for (k = 0; k < 2; k++)
                                if (v[k] > v[k + 1]) {
                                    tmp = v[k], v[k] = v[k + 1], v[k + 1] = tmp;
                                    s = -s;
                                }
                        for (k = 0; k < nf; k++)
                            if (fkey[k][0] == v[0] && fkey[k][1] == v[1] && fkey[k][2] == v[2])
                                break;
                        if (k == nf) {
                            if (nf == MAXF)
                                continue;
                            fkey[nf][0] = v[0], fkey[nf][1] = v[1], fkey[nf][2] = v[2];
                            fcount[nf] = 0;
                            fsign[nf] = s;
                            fopp[nf] = t[f];
                            nf++;
                        } else if (fsign[k] != -s) {
                            bad_faces++;
                        }
                        fcount[k]++;
                    }
                }
    for (fi = 0; fi < nf; fi++) {
        if (fcount[fi] > 2)
            bad_faces++;
        if (fcount[fi] == 1) { /* a hull face: no point strictly on the far side */
            int x;
            for (x = 0; x < n; x++)
                if (svam_orient3d_sign(pts[fkey[fi][0]], pts[fkey[fi][1]], pts[fkey[fi][2]],
                                       pts[x]) == -fsign[fi]) {
                    bad_faces++;
                    break;
                }
        }
    }
    (void)fopp;
    CHECK(ntets > 0);
    CHECK_MSG(bad_faces == 0, "%d bad faces among %d (%d tets)", bad_faces, nf, ntets);
    if (want6vol > 0)
        CHECK_MSG(vol6 == want6vol, "6·volume %g, hull %g", vol6, want6vol);
}

TEST(predicates_insphere_sos_triangulates_cube_corners_grids_and_lattice_spheres)
{
    double pts[64][3];
    uint64_t ids[64];
    int n, x, y, z, round;
    rng r = {12};
    for (round = 0; round < 4; round++) {
        int i;
        /* the 8 corners of a cube (all cospherical), ids shuffled */
        n = 0;
        for (x = 0; x < 2; x++)
            for (y = 0; y < 2; y++)
                for (z = 0; z < 2; z++) {
                    pts[n][0] = x * 0.5 + 7.25, pts[n][1] = y * 0.5 - 1, pts[n][2] = z * 0.5;
                    n++;
                }
        for (i = 0; i < n; i++)
            ids[i] = rng_next(&r) % 1000000;
        check_sos_triangulation((const double(*)[3])pts, ids, n, 6 * 0.125);
        /* the 3×3×3 grid and its 26 surface points */
        n = 0;
        for (x = 0; x < 3; x++)
            for (y = 0; y < 3; y++)
                for (z = 0; z < 3; z++)
                    if (round % 2 == 0 || x != 1 || y != 1 || z != 1) {
                        pts[n][0] = x, pts[n][1] = y, pts[n][2] = z;
                        ids[n] = rng_next(&r) % 1000000 + 1000000 * (uint64_t)n;
                        n++;
                    }
        check_sos_triangulation((const double(*)[3])pts, ids, n, 48);
    }
    /* the 30 lattice points of the sphere |p|² = 25 */
    n = 0;
    for (x = -5; x <= 5; x++)
        for (y = -5; y <= 5; y++)
            for (z = -5; z <= 5; z++)
                if (x * x + y * y + z * z == 25) {
                    pts[n][0] = x, pts[n][1] = y, pts[n][2] = z;
                    ids[n] = (uint64_t)(n * 37 % 30);
                    n++;
                }
    check_sos_triangulation((const double(*)[3])pts, ids, n, 0);
}

/* Brute-force 2D Delaunay, in a tilted plane, of a square lattice (every cell is a
 * cocircular quadruple) with svam_incircle3d_sos: the triangles must tile the lattice. */
TEST(predicates_incircle3d_sos_triangulates_a_tilted_square_lattice)
{
    /* u = (1,2,2), v = (2,1,−2): orthogonal, |u|² = |v|² = 9, u × v = (−6,6,−3), |u×v|² = 81 */
    double pts[25][3];
    uint64_t ids[25];
    int n = 0, i, j, a, b, c, d, bad = 0, ntri = 0, side = 4, round;
    const double N[3] = {-6, 6, -3};
    rng r = {13};
    for (round = 0; round < 3; round++) {
        long area2 = 0, want = 2L * side * side;
        n = 0;
        ntri = 0;
        for (i = 0; i <= side; i++)
            for (j = 0; j <= side; j++) {
                pts[n][0] = i + 2 * j + 0.75, pts[n][1] = 2 * i + j + 1.25;
                pts[n][2] = 2 * i - 2 * j - 2.5;
                ids[n] = round == 0 ? (uint64_t)n : rng_next(&r) % 100000 + 100000 * (uint64_t)n;
                n++;
            }
        if (round == 2) /* ids in another order than the points */
            for (i = 0; i < n; i++)
                ids[i] = (uint64_t)((i * 11) % 25);
        for (a = 0; a < n; a++)
            for (b = a + 1; b < n; b++)
                for (c = b + 1; c < n; c++) {
                    const double *q[4];
                    uint64_t qi[4];
                    double u[3], v[3], cr;
                    int ok = 1, k;
                    for (k = 0; k < 3; k++) {
                        u[k] = pts[b][k] - pts[a][k];
                        v[k] = pts[c][k] - pts[a][k];
                    }
                    cr = (u[1] * v[2] - u[2] * v[1]) * N[0] + (u[2] * v[0] - u[0] * v[2]) * N[1] +
                         (u[0] * v[1] - u[1] * v[0]) * N[2];
                    if (cr == 0)
                        continue;
                    q[0] = pts[a], q[1] = pts[b], q[2] = pts[c];
                    qi[0] = ids[a], qi[1] = ids[b], qi[2] = ids[c];
                    for (d = 0; d < n && ok; d++) {
                        int s;
                        if (d == a || d == b || d == c)
                            continue;
                        q[3] = pts[d];
                        qi[3] = ids[d];
                        s = svam_incircle3d_sos(q, qi);
                        bad += s == 0;
                        ok = s < 0;
                    }
                    if (ok) {
                        ntri++;
                        area2 += (long)fabs(cr / 81.0); /* twice the area, in lattice cells */
                    }
                }
        CHECK_MSG(bad == 0, "%d zero answers", bad);
        CHECK_MSG(area2 == want, "triangles cover %ld half-cells, lattice has %ld (%d tris)",
                  area2, want, ntri);
        CHECK(ntri == 2 * side * side);
    }
}

TEST(predicates_incircle3d_sos_agrees_with_insphere_sos_for_any_apex)
{
    rng r = {14};
    long bad = 0, n = 0;
    int i;
    for (i = 0; i < 20000; i++) {
        double pts[4][3], q[3];
        const double *p[4], *p5[5];
        uint64_t id[4], id5[5];
        int k, s, t, side;
        for (k = 0; k < 4; k++) { /* grid points of the plane z = 3 */
            pts[k][0] = rng_int(&r, -2, 2), pts[k][1] = rng_int(&r, -2, 2), pts[k][2] = 3;
            p[k] = pts[k];
            id[k] = (uint64_t)(k * 10 + rng_int(&r, 0, 9));
        }
        s = svam_incircle3d_sos(p, id);
        q[0] = rng_unit(&r), q[1] = rng_unit(&r), q[2] = 3 + (i % 2 ? 1 : -1) * (1 + rng_unit(&r));
        p5[0] = p[0], p5[1] = p[1], p5[2] = p[2], p5[3] = q, p5[4] = p[3];
        id5[0] = id[0], id5[1] = id[1], id5[2] = id[2], id5[3] = rng_next(&r) % 50, id5[4] = id[3];
        side = svam_orient3d_sign(p[0], p[1], p[2], q);
        if (side == 0) {
            bad += s != 0; /* p0, p1, p2 collinear */
            continue;
        }
        n++;
        t = side * svam_insphere_sos(p5, id5);
        bad += s != t || s == 0;
        /* orientation-free: a transposition of p0 and p1 keeps the answer */
        p5[0] = p[1], p5[1] = p[0];
        {
            const double *pp[4];
            uint64_t ii[4];
            pp[0] = p[1], pp[1] = p[0], pp[2] = p[2], pp[3] = p[3];
            ii[0] = id[1], ii[1] = id[0], ii[2] = id[2], ii[3] = id[3];
            bad += svam_incircle3d_sos(pp, ii) != s;
        }
    }
    CHECK(n > 5000);
    CHECK_MSG(bad == 0, "%ld disagreements", bad);
}

/* ---- segment / triangle intersection ------------------------------------------------------ */

typedef struct ivec {
    int64_t x, y, z;
} ivec;

static ivec iv(int64_t x, int64_t y, int64_t z)
{
    ivec v;
    v.x = x, v.y = y, v.z = z;
    return v;
}
static ivec isub(ivec a, ivec b) { return iv(a.x - b.x, a.y - b.y, a.z - b.z); }
static ivec icross(ivec a, ivec b)
{
    return iv(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static int64_t idot(ivec a, ivec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static int iszero(ivec a) { return a.x == 0 && a.y == 0 && a.z == 0; }

/* Are the convex hulls of P (np points) and Q (nq) disjoint? Separating-axis test over an
 * over-complete set of candidate axes that contains every facet normal of the Minkowski
 * difference for points, segments and triangles: edge×edge, (edge×edge)×edge, vertex
 * differences, edges, and (edge×w)×edge for vertex differences w. */
static int sat_disjoint(const ivec *P, int np, const ivec *Q, int nq)
{
    ivec E[6], W[9], axes[400];
    int ne = 0, nw = 0, na = 0, i, j, k;
    for (i = 0; i < np; i++)
        E[ne++] = isub(P[(i + 1) % np], P[i]);
    for (i = 0; i < nq; i++)
        E[ne++] = isub(Q[(i + 1) % nq], Q[i]);
    for (i = 0; i < np; i++)
        for (j = 0; j < nq; j++)
            W[nw++] = isub(P[i], Q[j]);
    for (i = 0; i < ne; i++) {
        axes[na++] = E[i];
        for (j = i + 1; j < ne; j++) {
            ivec c = icross(E[i], E[j]);
            axes[na++] = c;
            for (k = 0; k < ne; k++)
                axes[na++] = icross(c, E[k]);
        }
        for (j = 0; j < nw; j++)
            axes[na++] = icross(icross(E[i], W[j]), E[i]);
    }
    for (j = 0; j < nw; j++)
        axes[na++] = W[j];
    for (k = 0; k < na; k++) {
        int64_t pmin, pmax, qmin, qmax;
        if (iszero(axes[k]))
            continue;
        pmin = pmax = idot(axes[k], P[0]);
        qmin = qmax = idot(axes[k], Q[0]);
        for (i = 1; i < np; i++) {
            int64_t v = idot(axes[k], P[i]);
            pmin = v < pmin ? v : pmin;
            pmax = v > pmax ? v : pmax;
        }
        for (i = 1; i < nq; i++) {
            int64_t v = idot(axes[k], Q[i]);
            qmin = v < qmin ? v : qmin;
            qmax = v > qmax ? v : qmax;
        }
        if (pmax < qmin || qmax < pmin)
            return 1;
    }
    return 0;
}

/* Exact affine map used to move integer cases to non-integer doubles: axis permutation and
 * signs by code, scale 2^-3, dyadic translation. */
static void place(ivec v, int code, double out[3])
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    static const double off[3] = {1024.5, -3.25, 7.0};
    double in[3];
    int k;
    in[0] = (double)v.x, in[1] = (double)v.y, in[2] = (double)v.z;
    for (k = 0; k < 3; k++)
        out[k] = ((code >> (k + 3)) & 1 ? -1.0 : 1.0) * in[perm[code % 6][k]] * 0.125 + off[k];
}

static ivec rand_iv(rng *r, int m)
{
    return iv(rng_int(r, -m, m), rng_int(r, -m, m), rng_int(r, -m, m));
}

TEST(tritri_segment_triangle_matches_separating_axis_reference)
{
    rng r = {20};
    long bad = 0, hits = 0;
    int i;
    for (i = 0; i < 100000; i++) {
        ivec T[3], S[2];
        double t[3][3], p[3], q[3];
        const double *tp[3];
        int k, code = (i % 4 == 0) ? rng_int(&r, 0, 47) : 0, want, got;
        for (k = 0; k < 3; k++)
            T[k] = rand_iv(&r, 2);
        S[0] = rand_iv(&r, 2);
        S[1] = (i % 10 == 0) ? S[0] : rand_iv(&r, 2);
        for (k = 0; k < 3; k++) {
            place(T[k], code, t[k]);
            tp[k] = t[k];
        }
        place(S[0], code, p);
        place(S[1], code, q);
        want = !sat_disjoint(S, 2, T, 3);
        got = svam_segment_triangle_intersect(p, q, tp) != 0;
        bad += want != got;
        hits += want;
    }
    CHECK_MSG(bad == 0, "%ld disagreements", bad);
    CHECK(hits > 10000);
}

TEST(tritri_closed_intersection_matches_separating_axis_reference)
{
    rng r = {21};
    long bad = 0, hits = 0;
    int i;
    for (i = 0; i < 100000; i++) {
        ivec A[3], B[3];
        double a[3][3], b[3][3];
        const double *ap[3], *bp[3];
        int k, code = (i % 4 == 0) ? rng_int(&r, 0, 47) : 0, want, got;
        for (k = 0; k < 3; k++)
            A[k] = rand_iv(&r, 2);
        for (k = 0; k < 3; k++)
            B[k] = (i % 7 == 0 && k == 0) ? A[1] : rand_iv(&r, 2);
        if (i % 5 == 0) /* coplanar pairs: both in the plane z = 0 */
            for (k = 0; k < 3; k++)
                A[k].z = B[k].z = 0;
        for (k = 0; k < 3; k++) {
            place(A[k], code, a[k]);
            place(B[k], code, b[k]);
            ap[k] = a[k];
            bp[k] = b[k];
        }
        want = !sat_disjoint(A, 3, B, 3);
        got = svam_tri_tri_intersect(ap, bp) != 0;
        bad += want != got;
        bad += (svam_tri_tri_intersect(bp, ap) != 0) != want;
        hits += want;
    }
    CHECK_MSG(bad == 0, "%ld disagreements", bad);
    CHECK(hits > 10000 && hits < 90000);
}

/* d in the closed cone {α u1 + β u2 : α, β ≥ 0} of a non-degenerate angle (d in its plane) */
static int in_cone(ivec d, ivec u1, ivec u2)
{
    ivec n = icross(u1, u2);
    return idot(d, n) == 0 && idot(icross(u1, d), n) >= 0 && idot(icross(d, u2), n) >= 0;
}

/* Triangles (v, a1, a2) and (v, b1, b2) meet only at v iff their cones at v meet only in 0. */
static int cone_reference(ivec v, ivec a1, ivec a2, ivec b1, ivec b2)
{
    ivec u1 = isub(a1, v), u2 = isub(a2, v), w1 = isub(b1, v), w2 = isub(b2, v);
    ivec L = icross(icross(u1, u2), icross(w1, w2));
    if (!iszero(L)) {
        ivec mL = iv(-L.x, -L.y, -L.z);
        return (in_cone(L, u1, u2) && in_cone(L, w1, w2)) ||
               (in_cone(mL, u1, u2) && in_cone(mL, w1, w2));
    }
    return in_cone(u1, w1, w2) || in_cone(u2, w1, w2) || in_cone(w1, u1, u2) ||
           in_cone(w2, u1, u2);
}

static int nondegenerate(ivec a, ivec b, ivec c) { return !iszero(icross(isub(b, a), isub(c, a))); }

TEST(tritri_improper_matches_cone_and_side_references_for_shared_vertices)
{
    rng r = {22};
    long bad = 0, tested[3] = {0, 0, 0}, improper[3] = {0, 0, 0};
    int i;
    for (i = 0; i < 150000; i++) {
        ivec A[3], B[3];
        double a[3][3], b[3][3];
        const double *ap[3], *bp[3];
        uint64_t ia[3] = {1, 2, 3}, ib[3] = {4, 5, 6};
        int k, shared = i % 3, code = (i % 8 == 0) ? rng_int(&r, 0, 47) : 0, want, got;
        int rot = rng_int(&r, 0, 2);
        for (k = 0; k < 3; k++) {
            A[k] = rand_iv(&r, 2);
            B[k] = rand_iv(&r, 2);
        }
        if (i % 4 == 0) /* coplanar */
            for (k = 0; k < 3; k++)
                A[k].z = B[k].z = 0;
        /* B shares its first `shared` vertices with A's (B = (v, w, y)) */
        for (k = 0; k < shared; k++) {
            B[k] = A[k];
            ib[k] = ia[k];
        }
        if (!nondegenerate(A[0], A[1], A[2]) || !nondegenerate(B[0], B[1], B[2]))
            continue;
        if (shared == 0)
            want = !sat_disjoint(A, 3, B, 3);
        else if (shared == 1)
            want = cone_reference(A[0], A[1], A[2], B[1], B[2]);
        else {
            ivec e = isub(A[1], A[0]);
            ivec nx = icross(e, isub(A[2], A[0])), ny = icross(e, isub(B[2], A[0]));
            want = iszero(icross(nx, ny)) && idot(nx, ny) > 0;
        }
        /* present the vertices in a rotated order to exercise the index bookkeeping */
        for (k = 0; k < 3; k++) {
            place(A[(k + rot) % 3], code, a[k]);
            place(B[k], code, b[k]);
            ap[k] = a[k];
            bp[k] = b[k];
        }
        {
            uint64_t ra[3];
            for (k = 0; k < 3; k++)
                ra[k] = ia[(k + rot) % 3];
            got = svam_tri_tri_improper(ap, ra, bp, ib) != 0;
            bad += got != want;
            bad += (svam_tri_tri_improper(bp, ib, ap, ra) != 0) != want;
        }
        tested[shared]++;
        improper[shared] += want;
    }
    CHECK_MSG(bad == 0, "%ld disagreements", bad);
    for (i = 0; i < 3; i++)
        CHECK_MSG(tested[i] > 10000 && improper[i] > 500 && improper[i] < tested[i] - 500,
                  "shared %d: %ld tested, %ld improper", i, tested[i], improper[i]);
}

static int tt(const double a[3][3], const double b[3][3])
{
    const double *ap[3], *bp[3];
    int k;
    for (k = 0; k < 3; k++)
        ap[k] = a[k], bp[k] = b[k];
    return svam_tri_tri_intersect(ap, bp) != 0;
}

static int ti(const double a[3][3], const uint64_t *ia, const double b[3][3], const uint64_t *ib)
{
    const double *ap[3], *bp[3];
    int k;
    for (k = 0; k < 3; k++)
        ap[k] = a[k], bp[k] = b[k];
    return svam_tri_tri_improper(ap, ia, bp, ib) != 0;
}

TEST(tritri_hand_cases_crossing_touching_sharing_and_coplanar)
{
    static const double A[3][3] = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}};
    static const uint64_t ia[3] = {0, 1, 2}, inew[3] = {10, 11, 12};
    static const double cross[3][3] = {{0.5, 0.5, -1}, {0.5, 0.5, 1}, {3, 3, 0}};
    static const double above[3][3] = {{0, 0, 1}, {2, 0, 1}, {0, 2, 1}};
    static const double touch_in[3][3] = {{0.5, 0.5, 0}, {1, 1, 1}, {0, 1, 1}};
    static const double touch_vtx[3][3] = {{0, 0, 0}, {-1, 0, 1}, {0, -1, 1}};
    static const double fold[3][3] = {{0, 0, 0}, {2, 0, 0}, {0, 0, 1}};
    static const double same_side[3][3] = {{0, 0, 0}, {2, 0, 0}, {1, 0.5, 0}};
    static const double other_side[3][3] = {{0, 0, 0}, {2, 0, 0}, {1, -3, 0}};
    static const double cop_overlap[3][3] = {{0.5, 0.5, 0}, {3, 0.5, 0}, {0.5, 3, 0}};
    static const double cop_apart[3][3] = {{3, 3, 0}, {4, 3, 0}, {3, 4, 0}};
    static const double cop_touch[3][3] = {{1, 1, 0}, {2, 2, 0}, {1, 3, 0}};
    static const double cop_inside[3][3] = {{0.1, 0.1, 0}, {0.5, 0.1, 0}, {0.1, 0.5, 0}};
    static const double v_cross[3][3] = {{0, 0, 0}, {1, 1, -1}, {1, 1, 1}};
    static const double v_cop_apart[3][3] = {{0, 0, 0}, {1, -1, 0}, {-1, -1, 0}};
    static const double v_along_edge[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, -1, 0}};
    static const double collinear_tri[3][3] = {{-1, 1, 0}, {1, 1, 0}, {3, 1, 0}};
    static const double collinear_far[3][3] = {{-1, 1, 5}, {1, 1, 5}, {3, 1, 5}};
    uint64_t iv1[3] = {0, 11, 12}, ie[3] = {0, 1, 12};
    CHECK(tt(A, cross) && ti(A, ia, cross, inew));
    CHECK(!tt(A, above) && !ti(A, ia, above, inew));
    CHECK(tt(A, touch_in) && ti(A, ia, touch_in, inew));
    /* touching at a vertex: improper with distinct ids, fine when the vertex is shared */
    CHECK(tt(A, touch_vtx) && ti(A, ia, touch_vtx, inew) && !ti(A, ia, touch_vtx, iv1));
    /* sharing an edge */
    CHECK(tt(A, fold) && !ti(A, ia, fold, ie));
    CHECK(ti(A, ia, same_side, ie) && !ti(A, ia, other_side, ie));
    CHECK(ti(A, ia, A, ia)); /* the same face twice */
    /* coplanar */
    CHECK(tt(A, cop_overlap) && !tt(A, cop_apart) && tt(A, cop_touch) && tt(A, cop_inside));
    CHECK(tt(cop_inside, A));
    /* sharing a vertex */
    CHECK(ti(A, ia, v_cross, iv1) && !ti(A, ia, v_cop_apart, iv1) && ti(A, ia, v_along_edge, iv1));
    /* sharing an edge with a degenerate triangle lying on the edge's line */
    {
        static const double on_line[3][3] = {{0, 0, 0}, {2, 0, 0}, {3, 0, 0}};
        static const double beyond_w[3][3] = {{0, 0, 0}, {2, 0, 0}, {4, 0, 0}};
        static const double beyond_u[3][3] = {{0, 0, 0}, {2, 0, 0}, {-1, 0, 0}};
        CHECK(!ti(A, ia, on_line, ie) && !ti(on_line, ie, A, ia));
        CHECK(ti(on_line, ia, beyond_w, ie) && !ti(on_line, ia, beyond_u, ie));
    }
    /* degenerate (collinear) triangles are segments */
    CHECK(tt(A, collinear_tri) && tt(collinear_tri, A) && !tt(A, collinear_far));
    {
        double p[3] = {0.5, 0.5, -1}, q[3] = {0.5, 0.5, 1}, e[3] = {0.5, 0.5, 0};
        double cp[3] = {-1, 1, 0}, cq[3] = {3, 1, 0}, fp[3] = {-1, -1, 0}, vq[3] = {0, 0, 3};
        const double *t[3];
        t[0] = A[0], t[1] = A[1], t[2] = A[2];
        CHECK(svam_segment_triangle_intersect(p, q, t));  /* through the interior */
        CHECK(svam_segment_triangle_intersect(p, e, t));  /* ending on the face */
        CHECK(svam_segment_triangle_intersect(cp, cq, t)); /* coplanar, across an edge */
        CHECK(!svam_segment_triangle_intersect(fp, cp, t)); /* coplanar, outside */
        CHECK(svam_segment_triangle_intersect(vq, A[0], t)); /* ending at a vertex */
        q[2] = -0.5;
        CHECK(!svam_segment_triangle_intersect(p, q, t)); /* stops short */
    }
}

static const test_case cases[] = {
    T(predicates_sign_conventions_match_the_header_on_textbook_cases),
    T(predicates_orient_signs_match_bigint_on_random_inputs),
    T(predicates_incircle_insphere_signs_match_bigint_on_random_inputs),
    T(predicates_orient_signs_match_bigint_near_lines_and_planes),
    T(predicates_incircle_insphere_signs_match_bigint_near_circles_and_spheres),
    T(predicates_exact_zero_on_cospherical_and_coplanar_points_with_inexact_differences),
    T(predicates_signs_match_bigint_on_integer_grids_and_lattice_spheres),
    T(predicates_signs_match_bigint_at_extreme_magnitudes),
    T(predicates_antisymmetric_under_swaps_and_invariant_under_exact_translation),
    T(predicates_split_and_product_are_exact_and_fail_if_fma_contracted),
    T(predicates_signs_exact_when_products_need_all_106_bits),
    T(predicates_signs_match_bigint_when_points_share_coordinates_exactly),
    T(predicates_axis_rectangles_are_exactly_cocircular_and_near_rectangles_are_not),
    T(predicates_insphere_sos_matches_bigint_on_shared_coordinates_and_rectangles),
    T(predicates_insphere_sos_matches_the_perturbed_bigint_determinant),
    T(predicates_fixed_point_signs_match_bigint_on_grids_box_faces_and_spheres),
    T(predicates_fixed_point_signs_match_bigint_at_the_full_62_bit_range),
    T(predicates_fixed_point_conversion_is_exact_or_refused),
    T(predicates_limb_products_equal_the_portable_forms_and_bigint),
    T(predicates_insphere_sos_is_definite_and_antisymmetric_on_cospherical_points),
    T(predicates_insphere_sos_triangulates_cube_corners_grids_and_lattice_spheres),
    T(predicates_incircle3d_sos_triangulates_a_tilted_square_lattice),
    T(predicates_incircle3d_sos_agrees_with_insphere_sos_for_any_apex),
    T(tritri_segment_triangle_matches_separating_axis_reference),
    T(tritri_closed_intersection_matches_separating_axis_reference),
    T(tritri_improper_matches_cone_and_side_references_for_shared_vertices),
    T(tritri_hand_cases_crossing_touching_sharing_and_coplanar),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
