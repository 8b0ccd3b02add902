/* csg/exact.c — multiword integers (on geom/limbs.h, the limb arithmetic the fixed-point
 * predicates use too) and the filtered exact predicates on plane-based vertices used by
 * the Boolean.
 * Based on: plane-based geometry (Bernstein & Fussell 2009; Campen & Kobbelt 2010),
 * floating-point filters with a priori error bounds (Shewchuk 1997), falling back to
 * exact integer evaluation (the coefficients are integers of known size). */
#include "csg/internal.h"
#include "geom/limbs.h"
#include <math.h>

#define NL SVAM__BIG_LIMBS
/* Relative error factor used in every filter: a generous multiple of the unit roundoff
 * 2^-53 covering the few operations of each expression. */
#define FILTER_EPS 4e-15

void svam__big_set(svam__big *r, int64_t v)
{
    int i;
    r->w[0] = (svam__limb)v;
    for (i = 1; i < NL; i++)
        r->w[i] = svam__limb_neg_mask((svam__limb)v);
}

void svam__big_add(svam__big *r, const svam__big *a, const svam__big *b)
{
    svam__big t = *a;
    svam__limbs_add(t.w, b->w, NL);
    *r = t;
}

static void big_neg(svam__big *r, const svam__big *a)
{
    *r = *a;
    svam__limbs_negate(r->w, NL);
}

void svam__big_sub(svam__big *r, const svam__big *a, const svam__big *b)
{
    svam__big t = *a;
    svam__limbs_sub(t.w, b->w, NL);
    *r = t;
}

int svam__big_sign(const svam__big *a) { return svam__limbs_sign(a->w, NL); }

int svam__big_cmp(const svam__big *a, const svam__big *b)
{
    svam__big d;
    svam__big_sub(&d, a, b);
    return svam__big_sign(&d);
}

static int big_len(const svam__big *a)
{
    int n = NL;
    while (n > 0 && a->w[n - 1] == 0)
        n--;
    return n;
}

void svam__big_mul(svam__big *r, const svam__big *a, const svam__big *b)
{
    svam__big ma, mb, out;
    int sa = svam__big_sign(a), sb = svam__big_sign(b);
    int la, lb, i, j;
    if (sa < 0)
        big_neg(&ma, a);
    else
        ma = *a;
    if (sb < 0)
        big_neg(&mb, b);
    else
        mb = *b;
    la = big_len(&ma);
    lb = big_len(&mb);
    memset(&out, 0, sizeof out);
    for (i = 0; i < la; i++) {
        svam__limb carry = 0;
        if (!ma.w[i])
            continue;
        for (j = 0; j < lb && i + j < NL; j++) {
            svam__limb hi, lo;
            svam__limb_mul(ma.w[i], mb.w[j], &hi, &lo);
            lo += carry;
            hi += lo < carry;
            out.w[i + j] += lo;
            hi += out.w[i + j] < lo;
            carry = hi; /* a·b + 2(2^64 − 1) < 2^128: no carry out of hi */
        }
        if (i + j < NL)
            out.w[i + j] = carry;
    }
    if (sa * sb < 0)
        big_neg(r, &out);
    else
        *r = out;
}

double svam__big_to_double(const svam__big *a)
{
    svam__big m;
    int s = svam__big_sign(a), i;
    double x = 0.0;
    if (s < 0)
        big_neg(&m, a);
    else
        m = *a;
    for (i = NL - 1; i >= 0; i--) { /* by 32-bit halves, each step exact until the last */
        x = x * 4294967296.0 + (double)(uint32_t)(m.w[i] >> 32);
        x = x * 4294967296.0 + (double)(uint32_t)m.w[i];
    }
    return s < 0 ? -x : x;
}

/* ---- 192-bit integers for the determinants ----------------------------------------
 * Every determinant the Boolean evaluates has integer entries with at most one column
 * of plane offsets (|d| <= 2^53) and the others normal components (<= 2^36), so each
 * term is below 2^125 and the sum below 2^128: three 64-bit words in two's complement
 * hold it with room to spare, at a fraction of the cost of the general svam__big (which
 * remains for the rare products of two coordinates, up to 2^238). */
typedef svam__s192 s192;

static void s192_set(s192 *r, int64_t v)
{
    r->w[0] = (uint64_t)v;
    r->w[1] = r->w[2] = v < 0 ? ~(uint64_t)0 : 0;
}

static void s192_add(s192 *r, const s192 *a, const s192 *b)
{
    s192 t = *a;
    svam__limbs_add(t.w, b->w, 3);
    *r = t;
}

static void s192_neg(s192 *r, const s192 *a)
{
    *r = *a;
    svam__limbs_negate(r->w, 3);
}

static void s192_sub(s192 *r, const s192 *a, const s192 *b)
{
    s192 t = *a;
    svam__limbs_sub(t.w, b->w, 3);
    *r = t;
}

static int s192_sign(const s192 *a) { return svam__limbs_sign(a->w, 3); }

/* r = a·b (|a·b| < 2^191; b an integer-valued double with |b| <= 2^53). */
static void s192_mul(s192 *r, const s192 *a, double b)
{
    int neg = s192_sign(a) < 0;
    s192 m;
    uint64_t ub, h0, l0, h1, l1, r1;
    if (neg)
        s192_neg(&m, a);
    else
        m = *a;
    if (b < 0) {
        neg = !neg;
        b = -b;
    }
    ub = (uint64_t)b;
    svam__limb_mul(m.w[0], ub, &h0, &l0);
    svam__limb_mul(m.w[1], ub, &h1, &l1);
    r1 = h0 + l1;
    r->w[0] = l0;
    r->w[1] = r1;
    r->w[2] = h1 + m.w[2] * ub + (r1 < h0);
    if (neg)
        s192_neg(r, r);
}

/* a·b - c·d for integer-valued doubles. */
static void s192_minor(s192 *r, double a, double b, double c, double d)
{
    s192 x, y;
    s192_set(&x, (int64_t)a);
    s192_mul(&x, &x, b);
    s192_set(&y, (int64_t)c);
    s192_mul(&y, &y, d);
    s192_sub(r, &x, &y);
}

/* Exact det of the 3×3 matrix of integer-valued doubles m (row-major), bounded as above. */
static void det3_s192(const double m[9], s192 *out)
{
    s192 c, t, acc;
    /* a0 (a4 a8 - a5 a7) - a1 (a3 a8 - a5 a6) + a2 (a3 a7 - a4 a6) */
    s192_minor(&c, m[4], m[8], m[5], m[7]);
    s192_mul(&acc, &c, m[0]);
    s192_minor(&c, m[3], m[8], m[5], m[6]);
    s192_mul(&t, &c, m[1]);
    s192_sub(&acc, &acc, &t);
    s192_minor(&c, m[3], m[7], m[4], m[6]);
    s192_mul(&t, &c, m[2]);
    s192_add(out, &acc, &t);
}

static void s192_to_big(const s192 *d, svam__big *out)
{
    int i;
    for (i = 0; i < 3; i++)
        out->w[i] = d->w[i];
    for (i = 3; i < NL; i++)
        out->w[i] = svam__limb_neg_mask(d->w[2]);
}

/* Nearest-ish double of d (a few ulps; for approximate points only). */
static double s192_to_double(const s192 *d)
{
    const double two64 = 18446744073709551616.0;
    s192 m;
    double x;
    int neg = s192_sign(d) < 0;
    if (neg)
        s192_neg(&m, d);
    else
        m = *d;
    x = ((double)m.w[2] * two64 + (double)m.w[1]) * two64 + (double)m.w[0];
    return neg ? -x : x;
}

void svam__hom_coord(const svam__hom *h, int k, svam__big *out)
{
    s192_to_big(&h->c[k], out);
}

/* det of m in doubles and its permanent-like bound (same expression with |.|). */
static double det3_d(const double m[9], double *perm)
{
    double c0 = m[4] * m[8] - m[5] * m[7];
    double c1 = m[3] * m[8] - m[5] * m[6];
    double c2 = m[3] * m[7] - m[4] * m[6];
    double p0 = fabs(m[4] * m[8]) + fabs(m[5] * m[7]);
    double p1 = fabs(m[3] * m[8]) + fabs(m[5] * m[6]);
    double p2 = fabs(m[3] * m[7]) + fabs(m[4] * m[6]);
    *perm = fabs(m[0]) * p0 + fabs(m[1]) * p1 + fabs(m[2]) * p2;
    return m[0] * c0 - m[1] * c1 + m[2] * c2;
}

static int det3_sign(const double m[9])
{
    double perm, d = det3_d(m, &perm);
    s192 e;
    if (d > FILTER_EPS * perm)
        return 1;
    if (-d > FILTER_EPS * perm)
        return -1;
    det3_s192(m, &e);
    return s192_sign(&e);
}

static void normals(double m[9], const svam__plane *p, const svam__plane *q, const svam__plane *r)
{
    m[0] = p->a; m[1] = p->b; m[2] = p->c;
    m[3] = q->a; m[4] = q->b; m[5] = q->c;
    m[6] = r->a; m[7] = r->b; m[8] = r->c;
}

int svam__det3n_sign(const svam__plane *p, const svam__plane *q, const svam__plane *r)
{
    double m[9];
    normals(m, p, q, r);
    return det3_sign(m);
}

/* Cramer matrices of the system N v = -d: column k of N replaced by d (the minus sign is
 * applied to the result). */
static void cramer(double m[9], const double n[9], const double d[3], int k)
{
    int i;
    memcpy(m, n, 9 * sizeof(double));
    for (i = 0; i < 3; i++)
        m[3 * i + k] = d[i];
}

/* x >= 0 rounded up to a float (infinity beyond the float range: the filter then always
 * defers to exact arithmetic). */
static float bound_float(double x)
{
    float f;
    if (!(x < 3.0e38))
        return HUGE_VALF;
    f = (float)x;
    if ((double)f < x)
        f = nextafterf(f, HUGE_VALF);
    return f;
}

int svam__vtx_make(svam__vtx *v, const svam__plane *pl, int32_t i, int32_t j, int32_t k)
{
    double n[9], m[9], d[3], perm, w, s;
    int sw, c;
    const svam__plane *p = &pl[i], *q = &pl[j], *r = &pl[k];
    v->p[0] = i;
    v->p[1] = j;
    v->p[2] = k;
    normals(n, p, q, r);
    sw = det3_sign(n);
    if (!sw)
        return 0;
    d[0] = p->d;
    d[1] = q->d;
    d[2] = r->d;
    s = (double)sw;
    w = det3_d(n, &perm);
    v->h[3] = s * w;
    v->e[3] = bound_float(FILTER_EPS * perm);
    for (c = 0; c < 3; c++) {
        cramer(m, n, d, c);
        w = det3_d(m, &perm);
        v->h[c] = -s * w;
        v->e[c] = bound_float(FILTER_EPS * perm);
    }
    return 1;
}

void svam__vtx_exact(const svam__vtx *v, const svam__plane *pl, svam__hom *out)
{
    double n[9], m[9], d[3];
    const svam__plane *p, *q, *r;
    int c;
    if (v->p[0] < 0) { /* an input grid point: h is exact */
        for (c = 0; c < 4; c++)
            s192_set(&out->c[c], (int64_t)v->h[c]);
        return;
    }
    p = &pl[v->p[0]];
    q = &pl[v->p[1]];
    r = &pl[v->p[2]];
    normals(n, p, q, r);
    d[0] = p->d;
    d[1] = q->d;
    d[2] = r->d;
    det3_s192(n, &out->c[3]);
    for (c = 0; c < 3; c++) {
        cramer(m, n, d, c);
        det3_s192(m, &out->c[c]);
        s192_neg(&out->c[c], &out->c[c]);
    }
    if (s192_sign(&out->c[3]) < 0)
        for (c = 0; c < 4; c++)
            s192_neg(&out->c[c], &out->c[c]);
}

int svam__side_hom(const svam__hom *h, const svam__plane *q)
{
    /* |q·h| < 4·2^53·2^128: within the 192 bits */
    s192 acc, t;
    s192_mul(&acc, &h->c[0], q->a);
    s192_mul(&t, &h->c[1], q->b);
    s192_add(&acc, &acc, &t);
    s192_mul(&t, &h->c[2], q->c);
    s192_add(&acc, &acc, &t);
    s192_mul(&t, &h->c[3], q->d);
    s192_add(&acc, &acc, &t);
    return s192_sign(&acc);
}

int svam__side_filter(const svam__vtx *v, const svam__plane *q)
{
    double val = q->a * v->h[0] + q->b * v->h[1] + q->c * v->h[2] + q->d * v->h[3];
    double mag = fabs(q->a * v->h[0]) + fabs(q->b * v->h[1]) + fabs(q->c * v->h[2]) +
                 fabs(q->d * v->h[3]);
    double err = (fabs(q->a) * v->e[0] + fabs(q->b) * v->e[1] + fabs(q->c) * v->e[2] +
                  fabs(q->d) * v->e[3]) * (1.0 + 1e-12) + FILTER_EPS * mag;
    if (val > err)
        return 1;
    if (-val > err)
        return -1;
    return 0;
}

int svam__side(const svam__vtx *v, const svam__plane *pl, const svam__plane *q)
{
    double val = q->a * v->h[0] + q->b * v->h[1] + q->c * v->h[2] + q->d * v->h[3];
    double mag = fabs(q->a * v->h[0]) + fabs(q->b * v->h[1]) + fabs(q->c * v->h[2]) +
                 fabs(q->d * v->h[3]);
    double err = (fabs(q->a) * v->e[0] + fabs(q->b) * v->e[1] + fabs(q->c) * v->e[2] +
                  fabs(q->d) * v->e[3]) * (1.0 + 1e-12) + FILTER_EPS * mag;
    svam__hom h;
    if (val > err)
        return 1;
    if (-val > err)
        return -1;
    svam__vtx_exact(v, pl, &h);
    return svam__side_hom(&h, q);
}

int svam__dot_sign(const svam__plane *q, const svam__plane *r)
{
    double val = q->a * r->a + q->b * r->b + q->c * r->c;
    double mag = fabs(q->a * r->a) + fabs(q->b * r->b) + fabs(q->c * r->c);
    s192 acc, t;
    if (val > FILTER_EPS * mag)
        return 1;
    if (-val > FILTER_EPS * mag)
        return -1;
    s192_set(&acc, (int64_t)q->a);
    s192_mul(&acc, &acc, r->a);
    s192_set(&t, (int64_t)q->b);
    s192_mul(&t, &t, r->b);
    s192_add(&acc, &acc, &t);
    s192_set(&t, (int64_t)q->c);
    s192_mul(&t, &t, r->c);
    s192_add(&acc, &acc, &t);
    return s192_sign(&acc);
}

int svam__hom_equal(const svam__hom *a, const svam__hom *b)
{
    svam__big l, r, x, y;
    svam__big aw, bw;
    int k;
    s192_to_big(&a->c[3], &aw);
    s192_to_big(&b->c[3], &bw);
    for (k = 0; k < 3; k++) {
        s192_to_big(&a->c[k], &x);
        s192_to_big(&b->c[k], &y);
        svam__big_mul(&l, &x, &bw);
        svam__big_mul(&r, &y, &aw);
        if (svam__big_cmp(&l, &r) != 0)
            return 0;
    }
    return 1;
}

/* det of the 4×4 coefficient matrix of planes p[0..3], expanded along the offsets: each
 * minor (normals only) is below 2^110, each term below 2^163. */
static void det4_s192(const svam__plane *const p[4], s192 *out)
{
    s192 minor, t;
    double n[9];
    int i;
    s192_set(out, 0);
    for (i = 0; i < 4; i++) {
        normals(n, p[i == 0 ? 1 : 0], p[i <= 1 ? 2 : 1], p[i <= 2 ? 3 : 2]);
        det3_s192(n, &minor);
        s192_mul(&t, &minor, p[i]->d);
        if (i % 2)
            s192_add(out, out, &t);
        else
            s192_sub(out, out, &t);
    }
}

int svam__vtx_equal_planes(const svam__vtx *a, const svam__vtx *b, const svam__plane *pl)
{
    const svam__plane *q[4];
    int i, j, ns = 0, ua = -1, ub = -1;
    s192 d;
    if (a->p[0] < 0 || b->p[0] < 0)
        return -1;
    for (i = 0; i < 3; i++) {
        int in = 0;
        for (j = 0; j < 3; j++)
            in |= a->p[i] == b->p[j];
        if (in)
            q[ns++] = &pl[a->p[i]];
        else
            ua = i;
    }
    if (ns == 3)
        return 1;
    if (ns != 2)
        return -1;
    for (j = 0; j < 3; j++) {
        int in = 0;
        for (i = 0; i < 3; i++)
            in |= b->p[j] == a->p[i];
        if (!in)
            ub = j;
    }
    /* both are the point where the line q0 ∩ q1 meets their third plane: the same point
       exactly when the four planes meet in one point */
    q[2] = &pl[a->p[ua]];
    q[3] = &pl[b->p[ub]];
    det4_s192(q, &d);
    return s192_sign(&d) == 0;
}

void svam__vtx_point(const svam__vtx *v, const svam__plane *pl, double out[3])
{
    int k, ok = v->h[3] > 2.0 * v->e[3];
    if (ok) {
        double wlo = v->h[3] - v->e[3];
        for (k = 0; k < 3 && ok; k++) {
            double x = v->h[k] / v->h[3];
            double err = (v->e[k] + fabs(x) * v->e[3]) / wlo;
            if (!(err < 1e-7))
                ok = 0;
            out[k] = x;
        }
    }
    if (!ok) {
        svam__hom h;
        double w;
        svam__vtx_exact(v, pl, &h);
        w = s192_to_double(&h.c[3]);
        for (k = 0; k < 3; k++)
            out[k] = s192_to_double(&h.c[k]) / w;
    }
}
