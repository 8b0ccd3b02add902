/* geom/predicates_internal.h — internals of predicates.c and fixed.c under svam__ names:
 * error-free transformations, so that tests/geom can check them (and, with them, that the
 * build really compiles predicates.c without floating-point contraction), and a cheap
 * structural shortcut of the perturbed insphere for the Delaunay code. */
#ifndef SVAM_GEOM_PREDICATES_INTERNAL_H
#define SVAM_GEOM_PREDICATES_INTERNAL_H

#include <stdint.h>

/* If svam_insphere(p[0..4]) factors exactly with no expansion arithmetic (four of the
 * points in a plane parallel to a coordinate plane, or the corners of a rectangle with
 * sides along an axis), set *s to svam_insphere_sos(p, id) and return 1; else return 0.
 * Such determinants are mostly exact zeros, which the Delaunay code's double-double stage
 * cannot decide: it asks this first, when its floating-point filter fails. */
int svam__insphere_sos_factored(const double *const p[5], const uint64_t id[5], int *s);

/* order[] = 0..4 by increasing id: by decreasing perturbation of the lift (the order in
 * which the perturbation's cofactors decide, in predicates.c and fixed.c alike). */
void svam__id_order(const uint64_t id[5], int order[5]);

/* ---- Fixed-point points (exact integer evaluation, fixed.c) ----
 * A point set whose coordinates are all integers X = x·scale, |X| <= 2^61, at one power
 * of two `scale` (most grid and surface samples: see svam__fixed_scale) has its
 * orientation and insphere signs computed exactly in integer arithmetic, a few times
 * faster than the expansion stages and without their cost on exact zeros. The scaling
 * keeps every sign. */

/* The power of two s with |x·s| <= 2^61 for every |x| <= maxabs, as large as possible;
 * 0 when maxabs is 0, not finite, or too far from 1 (outside about 2^-900..2^1000). */
double svam__fixed_scale(double maxabs);

/* *X = x·scale and 1 if that is an integer of magnitude <= 2^61, else 0 (X untouched). */
int svam__to_fixed(double x, double scale, int64_t *X);

/* Exact sign of svam_orient3d of four fixed-point points (#3 int64 each). */
int svam__orient3d_fixed(const int64_t a[3], const int64_t b[3], const int64_t c[3],
                         const int64_t d[3]);

/* Exact sign of svam_insphere(X[0..4]) for fixed-point points. */
int svam__insphere_fixed_sign(const int64_t *const X[5]);

/* svam_insphere_sos(p, id) for the fixed-point images X of the points p. */
int svam__insphere_sos_fixed(const int64_t *const X[5], const uint64_t id[5]);

/* hi·2^64 + lo = a·b: as the fixed-point code computes it, and with 32-bit halves only
 * (the portable form, which the former equals when the compiler has no 128-bit type). */
void svam__mul_limb(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo);
void svam__mul_limb_halves(uint64_t a, uint64_t b, uint64_t *hi, uint64_t *lo);

/* hi·2^64 + lo = a·b in two's complement for signed a, b: as the fixed-point code
 * computes it, and in the portable form (which it equals without a 128-bit type). */
void svam__mul_s64(int64_t a, int64_t b, uint64_t *hi, uint64_t *lo);
void svam__mul_s64_portable(int64_t a, int64_t b, uint64_t *hi, uint64_t *lo);

/* Veltkamp split: a = hi + lo exactly, each of at most 26 significant bits. Under FMA
 * contraction of `c − a` the split degenerates to hi = a, lo = 0. */
void svam__veltkamp_split(double a, double *hi, double *lo);

/* Dekker product: a·b = x + y exactly with x = fl(a·b). */
void svam__two_product(double a, double b, double *x, double *y);

#endif
