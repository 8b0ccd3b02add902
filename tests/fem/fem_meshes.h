/* tests/fem/fem_meshes.h — structured tetrahedral meshes for the fem tests and benches:
 * a (jittered) grid of cubes split into 6 Kuhn tets, and a spherical shell from a
 * cube-sphere grid mapped radially. Arrays are plain malloc'd (not through a ctx). */
#ifndef SVAM_TESTS_FEM_MESHES_H
#define SVAM_TESTS_FEM_MESHES_H

#include "svam/common.h"

/* (nx+1)(ny+1)(nz+1) vertices on [0,nx h]×[0,ny h]×[0,nz h], 6 nx ny nz tets. Interior
 * vertices are moved by up to jitter·h per axis (deterministic from seed). Vertex
 * (i,j,k) has index i + (nx+1)(j + (ny+1)k). Returns 0 on success. */
int fem_grid_mesh(int nx, int ny, int nz, double h, double jitter, unsigned seed,
                  svam_tetmesh *m);

/* Shell r1 <= |x| <= r2: n×n cells per cube face, nr radial layers, 6 tets per cell.
 * Vertices of layer 0 lie on |x| = r1 and of layer nr on |x| = r2 exactly.
 * layer (optional out, malloc'd #nv ints) gets the radial layer of each vertex. */
int fem_shell_mesh(int n, int nr, double r1, double r2, svam_tetmesh *m, int **layer);

void fem_mesh_free(svam_tetmesh *m);

/* Randomly permute the vertex numbering (deterministic from seed). */
int fem_mesh_shuffle(svam_tetmesh *m, unsigned seed);

#endif
