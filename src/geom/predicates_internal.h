/* geom/predicates_internal.h — the error-free transformations of predicates.c, exported
 * under svam__ names so that tests/geom can check them (and, with them, that the build
 * really compiles predicates.c without floating-point contraction). */
#ifndef SVAM_GEOM_PREDICATES_INTERNAL_H
#define SVAM_GEOM_PREDICATES_INTERNAL_H

/* Veltkamp split: a = hi + lo exactly, each of at most 26 significant bits. Under FMA
 * contraction of `c − a` the split degenerates to hi = a, lo = 0. */
void svam__veltkamp_split(double a, double *hi, double *lo);

/* Dekker product: a·b = x + y exactly with x = fl(a·b). */
void svam__two_product(double a, double b, double *x, double *y);

#endif
