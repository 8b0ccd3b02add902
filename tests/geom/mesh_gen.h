/* tests/geom/mesh_gen.h — hand-built test meshes (cubes, UV spheres) in a growable
 * buffer, shared by the mesh tests and the mesh benchmark. Plain malloc (not the svam
 * allocator), so the counting allocator of the tests sees only the library's blocks. */
#ifndef SVAM_TESTS_MESH_GEN_H
#define SVAM_TESTS_MESH_GEN_H

#include "svam/common.h"

typedef struct gen_mesh {
    svam_mesh m;
    size_t vcap, tcap;
} gen_mesh;

void gen_init(gen_mesh *g);
void gen_free(gen_mesh *g);
/* append a vertex, return its index */
uint32_t gen_vertex(gen_mesh *g, double x, double y, double z);
void gen_triangle(gen_mesh *g, uint32_t a, uint32_t b, uint32_t c);
/* Axis-aligned cube [o, o+s]^3, 8 own vertices (index base + x + 2y + 4z), 12 triangles
 * counter-clockwise from outside (inward if inward != 0). Returns the first triangle. */
size_t gen_cube(gen_mesh *g, double ox, double oy, double oz, double s, int inward);
/* The same cube as a triangle soup: 3 own vertices per triangle (36 vertices). */
size_t gen_cube_soup(gen_mesh *g, double ox, double oy, double oz, double s);
/* UV sphere of radius r at c: nlat >= 2 rings of latitude bands, nlon >= 3 meridians;
 * 2 + (nlat-1)·nlon vertices, 2·nlon·(nlat-1) triangles, outward. */
void gen_sphere(gen_mesh *g, const double c[3], double r, int nlat, int nlon);

/* Box [0, size[0]] × [0, size[1]] × [0, size[2]] with every face an n×n grid of
 * squares, two triangles each, vertices shared (an indexed, closed, outward mesh). */
void gen_grid_box(gen_mesh *g, const double size[3], int n);

#endif
