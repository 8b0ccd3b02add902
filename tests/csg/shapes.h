/* tests/csg/shapes.h — small closed test solids (box, tetrahedron, UV sphere, Menger
 * sponge) and rigid transforms, shared by the csg tests and bench. */
#ifndef SVAM_TEST_CSG_SHAPES_H
#define SVAM_TEST_CSG_SHAPES_H

#include "svam/common.h"

/* Axis-aligned box [lo, hi], 12 outward triangles. */
svam_status shape_box(svam_ctx *ctx, const double lo[3], const double hi[3], svam_mesh *m);
/* Regular-ish tetrahedron of circumradius r centred at c. */
svam_status shape_tet(svam_ctx *ctx, const double c[3], double r, svam_mesh *m);
/* UV sphere: nu longitudes, nv latitudes (2 nu (nv - 1) triangles). */
svam_status shape_sphere(svam_ctx *ctx, const double c[3], double r, int nu, int nv, svam_mesh *m);
/* Level-k Menger sponge of side s at lo (unit cubes merged, outward). */
svam_status shape_menger(svam_ctx *ctx, int level, double s, svam_mesh *m);
/* Append b to a (a's arrays are reallocated). Reverse b's orientation if flip. */
svam_status shape_append(svam_ctx *ctx, svam_mesh *a, const svam_mesh *b, int flip);
/* x -> R x + t for a 3×3 row-major R. */
void shape_transform(svam_mesh *m, const double R[9], const double t[3]);
/* A random rotation from a seeded generator (state updated). */
void shape_random_rotation(unsigned long long *state, double R[9]);
double shape_rand(unsigned long long *state); /* uniform [0, 1) */

#endif
