/* svam/layers.h — interval volumes: from a P1 field on a tetrahedral mesh to the two
 * closed material solids of a layered metamaterial (pipeline step 6, docs/design.md §2).
 * Based on: marching tetrahedra over intervals ("interval volumes", Nielson & Sung 1997),
 * symbolic perturbation of ties, the truncated-power formula for band volumes.
 *
 * Typical use (u from svam_fem, 0 on the components and 1 on the cell boundaries):
 *     svam_layers_options o;
 *     svam_layers_result r;
 *     svam_layers_options_init(&o);
 *     o.layers = 10;                      (N)
 *     o.fill = 0.5;                       (f, the fraction of material 1)
 *     if (svam_layers_build(ctx, &tets, u, &o, &r) == SVAM_OK) {
 *         ... r.material[0], r.material[1], r.volume[], r.band_thickness_max[] ...
 *         svam_layers_result_free(ctx, &r);
 *     }
 *
 * The module works on a generic svam_tetmesh (V #nv×3 doubles, T #nt×4 uint32 positively
 * oriented: det[b−a, c−a, d−a] > 0) and a P1 field u (#nv doubles, linear in each tet).
 * It knows nothing of where the mesh or the field came from.
 *
 * Levels and bands. With N layers and fill factor f the field range [u_min, u_max] is
 * mapped to s = (u − u_min)/(u_max − u_min) ∈ [0, 1]. Period p covers 2p/N ≤ s <
 * (2p+2)/N: material 1 for 2p/N ≤ s < (2p+2f)/N, material 2 for the rest. The interface
 * levels are the distinct values {2p/N, (2p+2f)/N} strictly inside (0, 1), sorted
 * ascending: level index k = 0..nlevels−1. Band j (j = 0..nlevels) is the set between
 * level j−1 and level j (band 0 starts at s = −∞, the last band ends at +∞, so values
 * outside [u_min, u_max] join the first/last band). Band j is material 1 for even j and
 * material 2 for odd j: the band touching s = 0 (the component) is material 1. With
 * f = 0.5 there are exactly N bands. With N odd the last half period follows the same
 * rule (so with f < 0.5 it has two bands).
 *
 * Symbolic rule for ties: a vertex whose value equals a level counts as ABOVE it. The
 * classification of each vertex is computed once, so all tets agree. Geometrically a
 * level through a vertex produces zero-size pieces; those are removed (see below).
 *
 * Surfaces. material[k] is the closed boundary of material k+1's solid: (a) the level
 * surfaces between the materials (each one appears in both outputs with opposite
 * orientation), (b) the domain-boundary tet faces (faces of in-domain tets whose neighbour
 * is absent or out of domain) clipped to the material's part of the face. Faces between
 * two in-domain tets never appear. Every output is built watertight by construction: a
 * vertex on a tet edge is keyed by (sorted global vertex pair, level index); a point that
 * falls on a mesh vertex (value equal to the level, or an interpolated point within 64
 * ulps of an end of its edge, where rounding alone would decide whether nearby triangles
 * have zero area) IS that mesh vertex. Zero-area and coincident opposite pairs of
 * triangles that ties create are removed exactly (combinatorially, by vertex ids). Where
 * two parts of the same material touch only along an edge or at a vertex, the output is
 * made 2-manifold by pairing the triangles around such an edge by angle (each pair bounds
 * one wedge of material) and by giving each fan of triangles around a vertex its own copy
 * of the vertex: every edge is then used exactly twice (in opposite directions) and every
 * vertex has a single fan, counted by index. (Copies share coordinates, so a checker that
 * welds vertices by coordinates still sees the touching.)
 *
 * Volumes are computed independently of the surfaces, per tet, from the exact formula
 * for the volume of {x ∈ tet : u(x) < c} (docs/design.md §5) in a cancellation-free form
 * that is valid for equal vertex values, summed with compensated summation.
 *
 * Cost: one pass over the tets, O(nt + output). Memory: 12 bytes per mesh vertex (band and
 * point map), 16 bytes per tet for the neighbour table unless the caller passes one
 * (svam_tet_mesh_plc provides it as svam_tetmesh.N; 8 more bytes per vertex while it
 * is computed, and a table of up to 128 bytes per tet at the busiest vertex), and about
 * 150 bytes per output triangle at the peak (the edge pairing), released before
 * returning.
 * Without ties and with a manifold domain boundary (checked) the surfaces are manifold by
 * construction and the edge pairing is skipped. Measured on a shared, loaded 2-core
 * machine (bench/layers_bench: 1M-tet jittered grid, distance field, N = 10, 650k output
 * triangles in all): 8.7M–10.8M tets per CPU second with a given neighbour table,
 * 4.2M–4.9M including the neighbour computation (on that virtual machine first-touch
 * page faults cost ~3 ms per MB, most of the neighbour table's 72 ms; on recycled memory
 * the table alone takes 23–30 ms), 8M–9M with ties everywhere.
 *
 * Determinism and threads: the output depends only on the input (tets are visited in
 * order, points numbered in order of first use); reentrant, no global state.
 */
#ifndef SVAM_LAYERS_H
#define SVAM_LAYERS_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Material (1 or 2) of band j. */
#define SVAM_LAYERS_BAND_MATERIAL(j) (1 + (int)((j) & 1u))

/* "No neighbour" in a neighbour table. */
#define SVAM_LAYERS_NO_TET UINT32_MAX

typedef struct svam_layers_options {
    size_t struct_size;            /* = sizeof(svam_layers_options); set by _init */
    int layers;                    /* N >= 1; default 1 */
    double fill;                   /* f in (0, 1) (open interval); default 0.5 */
    const uint8_t *tet_in_domain;  /* #nt bytes, nonzero = in the domain; NULL = all.
                                      Borrowed, not copied. */
    double u_min, u_max;           /* field values mapped to s = 0 and s = 1; finite,
                                      u_min < u_max; default 0 and 1 */
    const uint32_t *neighbors;     /* optional #nt×4: neighbors[4t+i] is the tet across
                                      the face opposite vertex i of tet t, or
                                      SVAM_LAYERS_NO_TET. NULL: computed internally
                                      (svam_layers_tet_neighbors). Borrowed. Entries
                                      are range-checked (SVAM_E_INVALID_ARG); that they
                                      match T is trusted. */
    const double *levels;          /* optional #nlevels ascending interface levels in u
                                      units, strictly inside (u_min, u_max): they replace
                                      the ones N and f give (band j is still material 1
                                      for even j). Borrowed. NULL = from N and f. */
    size_t nlevels;
    double level_clearance;        /* length >= 0; default 0 (off). When > 0, vertex
                                      values are moved inside their own band (classes
                                      never change) until every level crossing on a tet
                                      edge lies at least level_clearance from both ends
                                      of the edge (a quarter of the edge on edges shorter
                                      than 4·level_clearance). Where a level passes close
                                      to a vertex, two sheets of it can pass on either
                                      side of a saddle vertex a hair apart; snapping the
                                      solids to a grid (the Boolean's) would make them
                                      touch. The caller's u is not modified; tri_level
                                      and the volumes refer to the moved values. */
} svam_layers_options;

/* Defaults as documented above. */
void svam_layers_options_init(svam_layers_options *opt);

/* Codes in tri_level for a triangle on a domain-boundary tet face: −1 − i where i = 0..3
 * is the tet's local face (the face opposite local vertex i). */
#define SVAM_LAYERS_FACE_CODE(i) (-1 - (int32_t)(i))

typedef struct svam_layers_result {
    svam_mesh material[2];   /* closed, outward-oriented, 2-manifold boundary of
                                material 1 (index 0) and material 2 (index 1); owned */
    uint32_t *tri_tet[2];    /* #material[k].nt: the tet each triangle lies in; owned */
    int32_t *tri_level[2];   /* #material[k].nt: the level index (0..nlevels−1) of a
                                level-surface triangle, or SVAM_LAYERS_FACE_CODE(i) for a
                                triangle on local face i of its tet; owned */
    double volume[2];        /* volume of each material (exact per-tet formula) */
    double *levels;          /* #nlevels doubles: the interface levels in u units
                                (u_min + s·(u_max − u_min)), ascending; owned */
    size_t nlevels;
    double *band_volume;     /* #nbands doubles: volume of band j (exact formula); owned */
    size_t nbands;           /* = nlevels + 1; band j is material SVAM_LAYERS_BAND_MATERIAL(j) */
    double *band_thickness_max;  /* #nbands doubles: the thickest the band gets, in length
                                    units: max over tets meeting band j of the local
                                    thickness w_j / |∇u| (w_j: the band's width in u,
                                    the first and last measured to u_min and u_max); tets
                                    with ∇u = 0 are skipped; owned */
    double *band_thickness_mean; /* #nbands doubles: volume-weighted mean of the local
                                    thickness over band j (0 if no tet counts); owned */
    double domain_volume;    /* Σ volume of the in-domain tets */
    size_t values_cleared;   /* vertex values moved by level_clearance */
} svam_layers_result;

/* Build both material solids. opt may be NULL (defaults: N = 1, i.e. one band, the whole
 * domain is material 1 and material[1] is empty). On failure *out is zeroed.
 * Preconditions: coordinates and u finite; tets positively oriented (not checked: a
 * negative tet gives inward triangles and negative volume); each face shared by at most
 * two tets (checked when the neighbour table is computed: SVAM_E_BAD_MESH).
 * Errors: SVAM_E_INVALID_ARG (N < 1, f ∉ (0,1), bad range, index out of range, NaN u,
 * more than 2^32−2 output vertices), SVAM_E_BAD_MESH, SVAM_E_NOMEM, SVAM_E_CANCELLED
 * (ctx->progress, stage "layers", asked to stop), SVAM_E_INTERNAL (an output invariant
 * failed: a bug). */
svam_status svam_layers_build(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                              const svam_layers_options *opt, svam_layers_result *out);

/* Free every array of r and zero it. NULL-safe. */
void svam_layers_result_free(svam_ctx *ctx, svam_layers_result *r);

/* The open isosurface u = level over the in-domain tets (tet_in_domain may be NULL = all),
 * with the same tie rule (u == level counts as above). Triangles are oriented with their
 * right-hand normal towards increasing u. Coincident opposite pairs (a level lying in a
 * face between two tets that are both below) cancel. On failure *out is zeroed.
 * Errors: SVAM_E_INVALID_ARG (level or u not finite, bad index), SVAM_E_NOMEM. */
svam_status svam_layers_isosurface(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                   double level, const uint8_t *tet_in_domain,
                                   svam_mesh *out);

/* Face adjacency: *neighbors becomes a new #nt×4 array (owned by the caller, free with
 * the ctx allocator, e.g. svam_layers_neighbors_free): entry 4t+i is the tet across the
 * face of t opposite its local vertex i, or SVAM_LAYERS_NO_TET. Cost O(nt): each tet is
 * listed under its smallest and second smallest vertex (the lists are threaded through
 * the output array), and each vertex's faces are matched in a small hash table; fast
 * when nearby tets and vertices have nearby indices (TetGen's output, grids), a few
 * times slower on a randomly numbered mesh. Errors: SVAM_E_BAD_MESH (a face shared by more than two tets,
 * or a repeated vertex in a tet), SVAM_E_INVALID_ARG (index out of range), SVAM_E_NOMEM. */
svam_status svam_layers_tet_neighbors(svam_ctx *ctx, const svam_tetmesh *m,
                                      uint32_t **neighbors);
void svam_layers_neighbors_free(svam_ctx *ctx, uint32_t *neighbors);

/* ---- Layer thickness ---------------------------------------------------------------
 * The thickness of a layer at a point is the distance between the two interfaces that
 * bound it, measured along the field line of u through the point (the interfaces' common
 * normal direction): the line is traced through the mesh both ways (in each tet along
 * the tet's constant ∇u, leaving through the exit face) until u reaches the band's lower
 * and upper level. The first band ends on the component (where the mesh ends); the last
 * band has no upper level and its line turns over the ridge u = 1 of a cell wall into the
 * neighbouring cell, whose last band is the other half of the same layer of the same
 * material. A line ends early where the mesh ends or where it enters a tet of weight 0
 * (the caller's weights say which tets are measured, e.g. the volume of each tet inside
 * an outline). When outline is given, a chord that crosses a tet with whole[t] = 0 (#nt
 * bytes: 0 for the tets the outline cuts) counts only if both its ends are inside the
 * outline (winding number): a chord that reaches the outline is not a chord of the kept
 * layer, and a layer is measured only where it is kept.
 * One sample per band a measured tet meets, from a point of the tet in that band,
 * weighted by the band's share of weight[t]. When more than 16384 tets have weight, about
 * 16384 are traced, tet t with probability p = min(1, 16384·weight[t] / Σ weight) chosen
 * by a hash of t (the same on every run), and its samples weigh 1/p more: the
 * percentiles are unbiased estimates of the volume's, within about 1% of its rank
 * (binomial standard error), and max is the thickest traced sample.
 * Flat tets (shape quality 6√2·volume / longest edge³ below 1e-3) start no sample, and a
 * line that needs more than 4096 steps (it circles an edge where neighbouring gradients
 * point against each other) or is longer than max_length (> 0; 0 = no bound: a layer
 * cannot be thicker than the measured region is wide) is dropped; all are counted in
 * *dropped (of the traced tets). The figures are
 * weighted percentiles: no single tet decides one, except max, the thickest sample. */
typedef struct svam_layers_thickness {
    double p1, p5, p50, p95, max; /* length units; the fraction q of the weighted volume
                                     lies in layers thinner than pq */
    double mean;                  /* weighted mean */
    double volume;                /* Σ weight of the samples */
    size_t samples;
} svam_layers_thickness;

/* out[k]: the samples whose band is material k+1 (SVAM_LAYERS_BAND_MATERIAL). levels
 * (#nlevels ascending, in u units, as svam_layers_result.levels), weight (#nt doubles,
 * >= 0; tets of weight 0 are neither sampled nor crossed), whole and outline (both or neither; NULL: no check) and
 * neighbors (#nt×4, or NULL: computed) are borrowed. Cost: O(min(#weighted tets, 16384) × tets per line). Errors: SVAM_E_INVALID_ARG,
 * SVAM_E_BAD_MESH (from the neighbour table), SVAM_E_NOMEM, SVAM_E_CANCELLED. */
svam_status svam_layers_measure_thickness(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                          const double *levels, size_t nlevels,
                                          const double *weight, const uint8_t *whole,
                                          const svam_mesh *outline, const uint32_t *neighbors,
                                          double max_length, svam_layers_thickness out[2],
                                          size_t *dropped);

/* ---- Equal layers --------------------------------------------------------------------
 * The levels k/N of u crowd the layers against small components (|∇u| falls away from
 * them like 1/r²) and spread them far out. svam_layers_equalize writes a field u_out
 * (#nv doubles, caller-allocated) whose level sets are level sets of u (each cell's u
 * remapped by an increasing piecewise-linear φ_c with φ_c(0) = 0 and φ_c(1) = 1), placed
 * so that the levels k/N of u_out bound layers of equal MEAN thickness in each cell,
 * measured over the weighted region (weight: #nt, e.g. each tet's volume inside the
 * outline): by the coarea formula the mean distance carried by a step du of u is the
 * area-weighted mean of 1/|∇u| over that level set, binned in 2048 steps of u per cell.
 * The last band of a cell is given half the thickness: it meets the last band of the
 * neighbouring cell across the wall (u = 1 on both sides), and the two make one layer.
 * Because walls (u = 1) and components (u = 0) keep their values, u_out is continuous
 * across cells. Level placement cannot remove the variation of |∇u| ALONG one level
 * set; it removes the variation from layer to layer. cell: #nt cell ids (< 0: none; the
 * vertices of a tet take its cell). A cell without measured volume keeps u. Borrowed
 * arrays; *cells_equalized (may be NULL) counts the cells remapped. Errors:
 * SVAM_E_INVALID_ARG, SVAM_E_NOMEM. */
svam_status svam_layers_equalize(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                 const int32_t *cell, const double *weight, int layers,
                                 double *u_out, size_t *cells_equalized);

/* Volume of {x ∈ tet : u(x) < c} divided by the tet's volume, for a linear field with
 * vertex values f[0..3] (any order, ties allowed), in [0, 1]. Exact formula of docs/design.md
 * §5 in a form without cancellation. */
double svam_layers_fraction_below(const double f[4], double c);

#ifdef __cplusplus
}
#endif
#endif
