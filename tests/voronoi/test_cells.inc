/* tests/voronoi/test_cells.inc — Voronoi cell cases (included by test_voronoi.c). */
#define CELL_CASES
