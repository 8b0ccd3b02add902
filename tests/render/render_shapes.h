/* tests/render/render_shapes.h — welded, outward test meshes with known sections
 * (boxes, an octahedron, latitude-longitude spheres, tori), allocated with malloc. */
#ifndef SVAM_TEST_RENDER_SHAPES_H
#define SVAM_TEST_RENDER_SHAPES_H
#include "svam/common.h"

#define PI 3.14159265358979323846

/* nv zeroed vertices, nt zeroed triangles */
svam_mesh alloc_mesh(size_t nv, size_t nt);
void free_mesh(svam_mesh *m);
svam_mesh box(double x0, double y0, double z0, double x1, double y1, double z1);
/* |x|+|y|+|z| = 1 */
svam_mesh octahedron(void);
/* nlon around, nlat bands (nlat even: a ring of vertices exactly at z = cz) */
svam_mesh sphere(double cx, double cy, double cz, double r, int nlon, int nlat);
/* around the z axis: major radius R, tube radius r, n × k quads */
svam_mesh torus(double R, double r, int n, int k);
#endif
