/* svam/predicates.h — exact geometric predicates, their symbolic perturbation for the
 * Delaunay code, and exact closed segment/triangle intersection tests.
 *
 * Exactness. Every function here decides its sign EXACTLY for any finite double input
 * (doubles are dyadic rationals and the predicates are polynomial), as long as no
 * intermediate overflows or underflows: keep every nonzero |coordinate| within
 * 2^-100..2^100, which is far beyond any physical model. A floating-point
 * filter with an error bound fixed at compile time answers the easy cases; the hard ones
 * fall back to Shewchuk's adaptive expansion arithmetic. No initialisation call, no
 * global state: every function is reentrant and thread-safe. The exact fall-back of
 * svam_insphere uses about 130 KB of stack; the others use at most a few KB.
 *
 * Sign conventions (read them; svam_orient3d is NOT Shewchuk's sign):
 *   svam_orient2d(a,b,c)     > 0  iff a, b, c are counter-clockwise;
 *                            = det[b−a; c−a].
 *   svam_orient3d(a,b,c,d)   > 0  iff the tetrahedron (a,b,c,d) has positive signed volume,
 *                            i.e. d lies on the side of plane abc into which the normal
 *                            (b−a)×(c−a) points; = det[b−a; c−a; d−a] = 6·volume.
 *                            This is the OPPOSITE sign of Shewchuk's orient3d.
 *   svam_incircle(a,b,c,d)   > 0  iff d is strictly inside the circle through a, b, c when
 *                            a, b, c are counter-clockwise (the sign flips with the
 *                            orientation of a, b, c).
 *   svam_insphere(a,b,c,d,e) > 0  iff e is strictly inside the sphere through a, b, c, d
 *                            when svam_orient3d(a,b,c,d) > 0 (flips with the orientation).
 * The double-valued functions return a value whose SIGN is exact (0 exactly when the
 * points are degenerate) and whose magnitude only approximates the determinant. Each is
 * antisymmetric: swapping two arguments flips the sign. The *_sign variants return the
 * exact sign as -1, 0 or +1.
 *
 * Arrays: a point is `const double[2]` (2D) or `const double[3]` (3D), read only, never
 * kept. Functions taking `const double *const p[k]` take k pointers to 3-double points.
 */
#ifndef SVAM_PREDICATES_H
#define SVAM_PREDICATES_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Exact predicates ---------------------------------------------------------------- */

double svam_orient2d(const double a[2], const double b[2], const double c[2]);
double svam_orient3d(const double a[3], const double b[3], const double c[3], const double d[3]);
double svam_incircle(const double a[2], const double b[2], const double c[2], const double d[2]);
double svam_insphere(const double a[3], const double b[3], const double c[3], const double d[3],
                     const double e[3]);

int svam_orient2d_sign(const double a[2], const double b[2], const double c[2]);
int svam_orient3d_sign(const double a[3], const double b[3], const double c[3],
                       const double d[3]);
int svam_incircle_sign(const double a[2], const double b[2], const double c[2],
                       const double d[2]);
int svam_insphere_sign(const double a[3], const double b[3], const double c[3],
                       const double d[3], const double e[3]);

/* ---- Symbolic perturbation for Delaunay (lifted-coordinate perturbation) -----------------
 *
 * The perturbation. Every point p carries an id (e.g. its index in the input); ids of
 * distinct points must be distinct and the same point must always carry the same id.
 * The point is lifted to the paraboloid with a perturbed height
 *      w(p) = |p|² + δ(id),   δ(id) = ε^(1 + rank(id)),  ε > 0 infinitesimal,
 * where rank orders the ids increasingly: the SMALLER the id, the LARGER the lift
 * (δ of a smaller id dominates δ of every larger one). Coordinates are NOT
 * perturbed, so svam_orient3d needs no perturbation and its zeros are real. This is the
 * perturbation of Devillers & Teillaud ("Perturbations for Delaunay and weighted Delaunay
 * 3D triangulations", 2011) / Lévy's PCK; the Delaunay triangulation of the perturbed
 * lifted points is a valid Delaunay triangulation of the real points, and (because only
 * heights are perturbed) it never contains a flat tetrahedron.
 *
 * What that gives, when the unperturbed insphere is 0: the perturbed determinant is
 * Σ_k δ(id_k)·cof_k with cof_k = (−1)^k·svam_orient3d(the four points other than p[k]),
 * so the answer is decided by the k with the smallest id whose four others are not
 * coplanar: svam_insphere_sos = −(−1)^k·sign(svam_orient3d(others of k)). Raising a lift
 * moves a point "outside": e.g. if p[4] has the smallest id and sits exactly on the
 * sphere of a positive tet p[0..3], it is outside (-1).
 *
 * How a Bowyer–Watson code uses it: a positively oriented tet (a,b,c,d) conflicts with p
 * iff svam_insphere_sos({a,b,c,d,p}) > 0. With an infinite vertex, the infinite tet over
 * hull facet (a,b,c) (oriented so that svam_orient3d(a,b,c,x) < 0 inside the hull)
 * conflicts with p iff svam_orient3d(a,b,c,p) > 0, or it is 0 and
 * svam_incircle3d_sos({a,b,c,p}) > 0 (equivalently: the finite tet under the facet
 * conflicts with p). Orientation tests (walks, visibility) use the exact
 * svam_orient3d_sign as is: there is deliberately no svam_orient3d_sos, because
 * perturbing coordinates for orientation would not be the perturbation insphere uses,
 * and with this perturbation no decision of the Delaunay needs one.
 */

/* Perturbed svam_insphere(p[0], p[1], p[2], p[3], p[4]) with ids id[0..4]:
 * +1 if p[4] is inside the perturbed sphere through p[0..3] when
 * svam_orient3d(p[0],p[1],p[2],p[3]) > 0 (the Bowyer–Watson conflict test: +1 = the tet
 * is in conflict with p[4]), -1 if outside. Antisymmetric under any odd permutation of the
 * five (point, id) pairs, like the determinant it perturbs. Never 0 unless all five points
 * are coplanar (impossible when p[0..3] is a real tetrahedron). Equal to
 * svam_insphere_sign whenever that is nonzero. */
int svam_insphere_sos(const double *const p[5], const uint64_t id[5]);

/* In-circle test of four COPLANAR 3D points under the same perturbation: +1 if p[3] is
 * inside the perturbed circle through p[0], p[1], p[2] (in their common plane), -1 if
 * outside. Orientation-free (there is no preferred side of a plane in 3D). Equals
 * sign(svam_orient3d(p0,p1,p2,q)) · svam_insphere_sos(p0,p1,p2,q,p3) for ANY q off the
 * plane and any id of q (q's lift does not matter when p0..p3 are coplanar); in
 * particular, for a hull facet (p0,p1,p2) and the finite tet (p0,p1,p2,q) under it, it is
 * the conflict test of p3 with the infinite tet over the facet when p3 lies in the
 * facet's plane. Precondition: the four points are coplanar (checked: returns 0 if not)
 * and p[0], p[1], p[2] are not collinear (returns 0 if they are). */
int svam_incircle3d_sos(const double *const p[4], const uint64_t id[4]);

/* ---- Exact intersection of closed segments and triangles ------------------------------
 * All closed: boundaries count. Degenerate triangles (collinear or coincident vertices)
 * are handled exactly as the point sets they are (a segment, a point). Nonzero = yes. */

/* Does the closed segment pq meet the closed triangle t[0] t[1] t[2]? */
int svam_segment_triangle_intersect(const double p[3], const double q[3],
                                    const double *const t[3]);

/* Do the closed triangles a and b share at least one point? */
int svam_tri_tri_intersect(const double *const a[3], const double *const b[3]);

/* Do mesh triangles a and b intersect IMPROPERLY? ia[k], ib[k] are the vertex ids (e.g.
 * welded vertex indices) of a[k], b[k]; equal ids mean the same vertex (the caller
 * guarantees equal coordinates), distinct ids are distinct vertices even if their
 * coordinates coincide. Precondition: the three ids of a triangle are distinct (a
 * triangle with a repeated id is degenerate; the result is then 1 iff the closed
 * triangles meet at all). Let S be the vertices the two triangles share by id:
 *   |S| = 0: improper iff the closed triangles meet at all;
 *   |S| = 1 (vertex v): improper iff they meet anywhere except at v;
 *   |S| = 2 (edge uv): improper iff they meet anywhere off the closed segment uv
 *            (i.e. they are coplanar and fold onto the same side of uv, or overlap);
 *   |S| = 3: improper (the same face twice).
 * Two distinct vertices at the same position therefore make the pair improper when that
 * position lies on both triangles. Returns 1 (improper) or 0. */
int svam_tri_tri_improper(const double *const a[3], const uint64_t ia[3],
                          const double *const b[3], const uint64_t ib[3]);

#ifdef __cplusplus
}
#endif
#endif
