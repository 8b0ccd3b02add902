/* geom/predicates_internal.h — internals of predicates.c exported under svam__ names: the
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

/* Veltkamp split: a = hi + lo exactly, each of at most 26 significant bits. Under FMA
 * contraction of `c − a` the split degenerates to hi = a, lo = 0. */
void svam__veltkamp_split(double a, double *hi, double *lo);

/* Dekker product: a·b = x + y exactly with x = fl(a·b). */
void svam__two_product(double a, double b, double *x, double *y);

#endif
