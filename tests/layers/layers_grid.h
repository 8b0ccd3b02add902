/* tests/layers/layers_grid.h — synthetic tet meshes for the layers tests and bench.
 * Based on: Kuhn's triangulation of the cube. */
#ifndef SVAM_TEST_LAYERS_GRID_H
#define SVAM_TEST_LAYERS_GRID_H

#include "svam/common.h"

/* Deterministic generator state and a draw in [0, 1). */
typedef struct grid_rng {
    uint64_t state;
} grid_rng;
double grid_rnd(grid_rng *r);

/* det[b−a, c−a, d−a] in doubles (6 × signed volume). */
double grid_orient(const double *a, const double *b, const double *c, const double *d);

/* Kuhn subdivision of an n³ grid of the unit cube into 6n³ positively oriented tets
 * (malloc'd V and T; free with grid_free); interior vertices moved by up to jitter·h per
 * axis (rng may be NULL when jitter is 0). Tet 6·cell + s lies in cell
 * i + n·(j + n·k). Returns 0, or 1 when out of memory. */
int grid_mesh(svam_tetmesh *m, int n, double jitter, grid_rng *rng);
void grid_free(svam_tetmesh *m);

#endif
