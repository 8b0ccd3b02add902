/* voronoi/internal.h — private helpers shared by the voronoi module's files. */
#ifndef SVAM_VORONOI_INTERNAL_H
#define SVAM_VORONOI_INTERNAL_H

#include "core/internal.h"
#include "geom/internal.h"
#include "svam/voronoi.h"
#include "svam/predicates.h"

/* Sign (-1, 0, 1) of the exact orientation det[b−a, c−a, d−a]. */
#define VOR_ORIENT(a, b, c, d) svam_orient3d_sign((a), (b), (c), (d))

static inline int svam__sgn(double x) { return (x > 0) - (x < 0); }

/* BRIO order of pts (#n×3): order (#n) receives a permutation of 0..n-1. */
svam_status svam__brio_order(svam_ctx *ctx, const double *pts, size_t n, uint32_t *order);

/* (3·bits)-bit Hilbert index of integer coordinates < 2^bits, bits <= 21. */
uint64_t svam__hilbert3(uint32_t x, uint32_t y, uint32_t z, int bits);

/* Upper bound of the number of samples svam__sample_mesh adds for m at spacing h. */
double svam__sample_count(const svam_mesh *m, double h);

/* Append the samples of m at spacing h (vertices, edge points, barycentric grid) to pts
 * (elements double[3]) and their label to lab (elements int32). */
svam_status svam__sample_mesh(svam_ctx *ctx, const svam_mesh *m, double h, int32_t label,
                              svam__vec *pts, svam__vec *lab);

/* The components and a BVH over all their triangles (boxes of triangle g: component
 * tri_comp[g], triangle tri_local[g] of it), for svam__sample_feet. Borrowed. */
typedef struct svam__sample_scene {
    const svam_mesh *comp;
    const struct svam__bvh *bvh;
    const uint32_t *tri_comp, *tri_local;
} svam__sample_scene;

/* For each of the pts->len samples so far (labels in lab): when another component
 * passes within radius, append the closest point of the nearest such component as
 * its sample (label of that component). gap (elements double) is extended to the new
 * length: the distance to the nearest other component for the samples that have a
 * foot and for the feet, HUGE_VAL for the others (existing entries are kept). */
svam_status svam__sample_feet(svam_ctx *ctx, const svam__sample_scene *sc, double radius,
                              svam__vec *pts, svam__vec *lab, svam__vec *gap);

/* ---- cells: cells.c (the complex), cells_check.c (exact checks), cells_driver.c ---- */

/* The components' triangles in one BVH: box g is triangle tri_local[g] of component
 * tri_comp[g] (g over the components in order, then their triangles). */
typedef struct svam__comp_tris {
    svam__bvh bvh;
    uint32_t *tri_comp, *tri_local;
    size_t ntri;
} svam__comp_tris;

/* Build ct over comp[0..ncomp) (ct is zeroed first; freed again on failure). */
svam_status svam__comp_tris_build(svam_ctx *ctx, const svam_mesh *comp, size_t ncomp,
                                  svam__comp_tris *ct);
void svam__comp_tris_free(svam_ctx *ctx, svam__comp_tris *ct);

/* SVAM_E_GEOMETRY naming both components and triangles when two components share a
 * point (exact), else SVAM_OK. */
svam_status svam__cells_check_overlap(svam_ctx *ctx, const svam_mesh *comp,
                                      const svam__comp_tris *sc);

/* SVAM_E_GEOMETRY when a facet of cells meets a component surface (exact); *ca gets the
 * component met and *cb the other cell of that facet (-1: the box). No message set. */
svam_status svam__cells_check_facets(svam_ctx *ctx, const svam_mesh *comp,
                                     const svam__comp_tris *sc, const svam_cells *cells,
                                     int *ca, int *cb);

/* The cells of the Delaunay d whose sites carry the labels vlab (#d->nv; -1 for the far
 * sentinels, every other site a component < ncomp) inside out->box: fills out's V, T,
 * label, cell_first, cell_tris, cell_flip, cell_volume, nv and nt, after checking every
 * cell closed, consistently oriented and the volumes summing to the box (else
 * SVAM_E_INTERNAL). pairmin (#ncomp×ncomp, or NULL) receives the smallest distance
 * between sites of components i and j that share a facet (HUGE_VAL where none do). */
svam_status svam__cells_from_delaunay(svam_ctx *ctx, const svam_delaunay *d,
                                      const int32_t *vlab, size_t ncomp, double *pairmin,
                                      svam_cells *out);

#endif
