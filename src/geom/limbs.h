/* geom/limbs.h — fixed-width two's complement integers in 64-bit limbs (least significant
 * first): products of two limbs, sums with carry, negation and sign. One implementation
 * for every exact integer evaluation of svam: the fixed-point predicates (geom/fixed.c)
 * and the Boolean's plane-based arithmetic (csg/exact.c). Static inline: these run in the
 * innermost loops of both.
 * Based on: schoolbook multiword arithmetic (Knuth, TAOCP vol. 2, 4.3.1). */
#ifndef SVAM_GEOM_LIMBS_H
#define SVAM_GEOM_LIMBS_H

#include <stdint.h>

typedef uint64_t svam__limb;

/* hi·2^64 + lo = a·b, with 32-bit halves (portable C99). */
static inline void svam__limb_mul_halves(svam__limb a, svam__limb b, svam__limb *hi,
                                         svam__limb *lo)
{
    svam__limb a0 = a & 0xFFFFFFFFu, a1 = a >> 32, b0 = b & 0xFFFFFFFFu, b1 = b >> 32;
    svam__limb p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    svam__limb mid = (p00 >> 32) + (p01 & 0xFFFFFFFFu) + (p10 & 0xFFFFFFFFu);
    *lo = (mid << 32) | (p00 & 0xFFFFFFFFu);
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
}

/* SVAM_PORTABLE_INT128 forces the portable products even where the compiler has a
 * 128-bit type (the sanitizer build of scripts/test.sh does, so both forms are tested). */
#if defined(__SIZEOF_INT128__) && !defined(SVAM_PORTABLE_INT128)
#define SVAM__HAVE_U128 1
#endif

#if defined(SVAM__HAVE_U128)
/* The compiler's 128-bit type where it has one (one instruction on 64-bit targets); the
 * same value as svam__limb_mul_halves (tests/geom compares them). */
__extension__ typedef unsigned __int128 svam__u128;
static inline void svam__limb_mul(svam__limb a, svam__limb b, svam__limb *hi, svam__limb *lo)
{
    svam__u128 p = (svam__u128)a * b;
    *hi = (svam__limb)(p >> 64);
    *lo = (svam__limb)p;
}
#else
static inline void svam__limb_mul(svam__limb a, svam__limb b, svam__limb *hi, svam__limb *lo)
{
    svam__limb_mul_halves(a, b, hi, lo);
}
#endif

/* Sums and differences with carry (c: 0 or 1 in, the carry or borrow out). */
static inline svam__limb svam__limb_adc(svam__limb a, svam__limb b, svam__limb *c)
{
    svam__limb s = a + b, t = s + *c;
    *c = (s < a) | (t < s);
    return t;
}

static inline svam__limb svam__limb_sbb(svam__limb a, svam__limb b, svam__limb *c)
{
    svam__limb d = a - b, t = d - *c;
    *c = (a < b) | (d < *c);
    return t;
}

/* r += a, or r −= a (n limbs, modulo 2^(64·n)). */
static inline void svam__limbs_add(svam__limb *r, const svam__limb *a, int n)
{
    svam__limb c = 0;
    int i;
    for (i = 0; i < n; i++)
        r[i] = svam__limb_adc(r[i], a[i], &c);
}

static inline void svam__limbs_sub(svam__limb *r, const svam__limb *a, int n)
{
    svam__limb c = 0;
    int i;
    for (i = 0; i < n; i++)
        r[i] = svam__limb_sbb(r[i], a[i], &c);
}

/* r = −r (n limbs). */
static inline void svam__limbs_negate(svam__limb *r, int n)
{
    svam__limb c = 1;
    int i;
    for (i = 0; i < n; i++)
        r[i] = svam__limb_adc(~r[i], 0, &c);
}

/* The all-ones limb if the limb top (the most significant) is negative, else 0: the
 * sign extension of a two's complement value. */
static inline svam__limb svam__limb_neg_mask(svam__limb top) { return (svam__limb)0 - (top >> 63); }

/* −1, 0 or 1: the sign of the n-limb value x. */
static inline int svam__limbs_sign(const svam__limb *x, int n)
{
    int i;
    if (x[n - 1] >> 63)
        return -1;
    for (i = 0; i < n; i++)
        if (x[i])
            return 1;
    return 0;
}

#endif
