/* svam/voronoi.h — exact 3D Delaunay tetrahedralization and one Voronoi cell per
 * component (step 3 of the svam pipeline, docs/design.md §2).
 *
 * 1. svam_delaunay3d: incremental Delaunay (Bowyer–Watson cavities) of a point set,
 *    points inserted in a BRIO order (random rounds, Hilbert-sorted inside a round) and
 *    located by a visibility walk from the last created tetrahedron. Every decision is
 *    an exact predicate of svam/predicates.h: svam_orient3d for orientation, and
 *    svam_insphere_sos (symbolic perturbation of the lifted coordinate, by point index)
 *    for the empty-sphere test, so degenerate inputs (grids, points on box faces, on
 *    spheres, coplanar hull facets) get one definite, consistent triangulation with no
 *    epsilon anywhere. The hull is closed by an infinite vertex; a point lying in the
 *    plane of a hull facet conflicts with the infinite tetrahedron over that facet iff it
 *    conflicts with the finite tetrahedron under it (the perturbed sphere restricted to
 *    the facet's plane is the facet's perturbed circle), which is what keeps flat
 *    tetrahedra out of the result.
 *    Exactly coincident input points are merged: vmap says which vertex each input
 *    point became.
 *
 * 2. svam_voronoi_cells: given the component meshes, samples their surfaces, labels each
 *    sample by its component, computes the Delaunay tetrahedralization of the samples
 *    plus 8 far "sentinel" sites (the corners of a cube of side 6 L around the box of
 *    side L: every sample's Voronoi cell is bounded and no sentinel's cell reaches into
 *    the box), and returns for each component the union of
 *    its samples' Voronoi cells clipped to the bounding box: the cells partition the box.
 *    The combinatorics come from the exact predicates only; every output vertex is
 *    identified by what defines it (a class of co-spherical Delaunay tetrahedra = one
 *    Voronoi vertex; a Voronoi edge and a box plane; a Voronoi facet and a box edge; a
 *    box corner), so neighbouring cells share their facets exactly. Co-spherical
 *    Delaunay tets (exact svam_insphere == 0 across a face) are one Voronoi vertex.
 *    Samples are moved by a deterministic pseudo-random offset of at most 1e-3 h per axis
 *    (1e-3 of the gap for the mirrored samples of a gap narrower than h)
 *    before triangulating: symmetric inputs (boxes facing each other) otherwise make
 *    exactly co-circular sites of different components, where the union of one
 *    component's cells is genuinely non-manifold (two of its cells touching along an
 *    edge). The exact checks are made against the true component surfaces.
 *    Components nested inside one another are not detected (only touching/overlapping).
 *
 * All output arrays are allocated through ctx's allocator and owned by the caller, who
 * releases them with svam_delaunay_free / svam_cells_free (same ctx). On failure the
 * outputs are zeroed and nothing is leaked.
 */
#ifndef SVAM_VORONOI_H
#define SVAM_VORONOI_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Delaunay ------------------------------------------------------------------------ */

typedef struct svam_delaunay_options {
    size_t struct_size;   /* = sizeof(svam_delaunay_options); set by _init */
    int no_sort;          /* nonzero: insert in input order (no BRIO / Hilbert sort);
                             for tests — much slower on large inputs */
} svam_delaunay_options;

void svam_delaunay_options_init(svam_delaunay_options *opt);

/* The result. Vertex ids are 0..nv-1, numbered in order of first occurrence in the input
 * (vertex k has the coordinates of the first input point that maps to it).
 *   V     #nv×3 doubles: the distinct points;
 *   T     #nt×4 uint32: the finite tetrahedra, every one positively oriented
 *         (svam_orient3d(V[a], V[b], V[c], V[d]) > 0, i.e. det[b−a, c−a, d−a] > 0);
 *   N     #nt×4 int32: N[4t+i] is the tetrahedron across the face opposite T[4t+i]
 *         (-1 when that face is on the convex hull);
 *   vmap  #n uint32: input point -> vertex id;
 *   ndup  number of input points that duplicated an earlier one (n - nv). */
typedef struct svam_delaunay {
    double *V;
    uint32_t *T;
    int32_t *N;
    uint32_t *vmap;
    size_t n, nv, nt, ndup;
} svam_delaunay;

/* Delaunay tetrahedralization of pts (#n×3 doubles, finite). opt may be NULL (defaults).
 * The triangulation is the unique Delaunay tetrahedralization when the points are in
 * general position, and otherwise the one selected by the symbolic perturbation (which
 * depends on the input order of the points, never on the insertion order).
 * Errors: SVAM_E_INVALID_ARG (NULL pointers, non-finite coordinate — named),
 * SVAM_E_GEOMETRY (fewer than 4 distinct points, or all points coplanar),
 * SVAM_E_LIMIT (more than 2^29 tetrahedra), SVAM_E_NOMEM, SVAM_E_CANCELLED (progress
 * stage "delaunay"). */
svam_status svam_delaunay3d(svam_ctx *ctx, const double *pts, size_t n,
                            const svam_delaunay_options *opt, svam_delaunay *out);

/* Free every array and zero *d. NULL-safe. */
void svam_delaunay_free(svam_ctx *ctx, svam_delaunay *d);

/* ---- Voronoi cells ----------------------------------------------------------------- */

/* The most sites a cell build samples by default (svam_cells_options.max_sites). */
#define SVAM_CELLS_DEFAULT_MAX_SITES ((size_t)4000000)

typedef struct svam_cells_options {
    size_t struct_size;   /* = sizeof(svam_cells_options); set by _init */
    double box_scale;     /* default 5: the box is a cube centred on the centre of the
                             components' joint bounding box, of side
                             box_scale × D, where D is the largest distance between two
                             components' bounding-box centres (with one component: its
                             bounding-box diagonal). The side is then enlarged, if
                             needed, so that the box contains every component's bbox
                             and extra_bbox (when set) with a margin of 10% of D on
                             every side. */
    double spacing;       /* h > 0: sample every surface so that no two neighbouring
                             samples along an edge or inside a triangle are more than h
                             apart (vertices are always samples; each edge is split into
                             ceil(length / h) steps, each triangle into a barycentric grid
                             of ceil(longest edge / h) steps). If a cell facet then meets
                             a component: SVAM_E_GEOMETRY naming the two components.
                             0 = automatic: h = (largest component bbox diagonal) / 20,
                             halved while a cell facet meets a component (at most 8
                             times). Either way, where two components come within 2 h
                             of each other, every sample of one whose closest point on
                             the other is a mutual closest point (faces facing each
                             other across the gap) gets that point as a sample of the
                             other: the two sides of a narrow gap are sampled as mirror
                             images, so the facets between them lie on its mid-surface
                             at any spacing, and the cost does not grow with
                             (size / gap)^2. max_sites bounds the result. */
    size_t max_sites;     /* 0 = SVAM_CELLS_DEFAULT_MAX_SITES: refuse (SVAM_E_LIMIT)
                             finer samplings */
    int has_extra_bbox;   /* nonzero: extra_bbox is set (e.g. the shapefile's bbox) */
    double extra_bbox[6]; /* {xmin, ymin, zmin, xmax, ymax, zmax} the box must contain */
    int skip_checks;      /* nonzero: skip the exact "no cell facet crosses a component"
                             test (for benchmarks) */
    const char *const *names; /* NULL, or #ncomp names (e.g. the file names) the messages
                             give besides the components' numbers; borrowed, NULL or ""
                             entries are left out */
} svam_cells_options;

void svam_cells_options_init(svam_cells_options *opt);

/* The cells. One vertex array for everything.
 *   V        #nv×3 doubles, every vertex of every cell (each once);
 *   T        #nt×3 uint32: the interface complex: every facet between two different
 *            cells ONCE, and every piece of the box surface once;
 *   label    #nt×2 int32: label[2i] is the cell behind triangle i, label[2i+1] the cell
 *            its right-hand normal points into (-1 = outside the box). Cells are numbered
 *            like the components (0..ncomp-1); label[2i] is never -1;
 *   cell_first #ncomp+1 uint32, cell_tris #cell_first[ncomp] uint32: the triangles of
 *            cell c are the entries cell_tris[cell_first[c] .. cell_first[c+1]) (indices
 *            into T); cell_flip (same shape, 0/1) says which of them must be reversed
 *            for the cell's boundary to be outward (those whose label[2i+1] == c);
 *   cell_volume #ncomp doubles: each cell's volume; box[6] the box (as extra_bbox);
 *   sites    #nsites×3 doubles and site_label #nsites int32: the Delaunay sites (the
 *            8 sentinels last, labelled -1); ntets: finite Delaunay tetrahedra;
 *   spacing: the h that was used. */
typedef struct svam_cells {
    double *V;
    uint32_t *T;
    int32_t *label;
    uint32_t *cell_first;
    uint32_t *cell_tris;
    unsigned char *cell_flip;
    double *cell_volume;
    double *sites;
    int32_t *site_label;
    size_t nv, nt, ncomp, nsites, ntets;
    double box[6];
    double spacing;
} svam_cells;

/* Voronoi cell of each component (components: #ncomp closed meshes; opt may be NULL).
 * Guarantees (each verified before returning; a failed verification is
 * SVAM_E_INTERNAL): each cell is a closed, outward, 2-manifold triangle mesh inside the
 * box; two cells share their common facets exactly (same vertices, opposite
 * orientation); the volumes sum to the box volume; no cell facet crosses or touches a
 * component surface (exact triangle–triangle tests), so cell c contains component c and
 * no part of any other.
 * Messages number components from 1 (like the CLI), arrays from 0.
 * Errors: SVAM_E_INVALID_ARG (no components, bad options, invalid mesh),
 * SVAM_E_GEOMETRY (two components overlap/touch, or are too close for the spacing: the
 * message names both and their distance), SVAM_E_LIMIT (too many sites), SVAM_E_NOMEM,
 * SVAM_E_CANCELLED. */
svam_status svam_voronoi_cells(svam_ctx *ctx, const svam_mesh *components, size_t ncomp,
                               const svam_cells_options *opt, svam_cells *out);

/* Cell c as a standalone outward mesh (compact vertex numbering, allocated). */
svam_status svam_cells_extract(svam_ctx *ctx, const svam_cells *cells, size_t c,
                               svam_mesh *out);

void svam_cells_free(svam_ctx *ctx, svam_cells *c);

/* ---- Cleaning the interface complex ------------------------------------------------
 * (src/voronoi/clean.c) The raw Voronoi complex of dense surface samples has clusters of
 * Voronoi vertices a few 1e-6 h apart (near-cospherical sites), tiny edges, and long
 * needle facets far from the components: TetGen's quality refinement on it takes
 * minutes. svam_cells_clean simplifies it with two local operations that never create
 * coordinates:
 *  - half-edge collapse a -> b (a moves onto the existing vertex b), shortest edge
 *    first (ties by vertex ids), in passes: (1) edges shorter than min_edge, normal
 *    turn <= max_normal_turn_deg; (2) the edges (shorter than h) of needles (smallest
 *    angle < 15 degrees), same bound; (3) decimation of flat regions: edges of any
 *    length shorter than half their distance to the nearest component sample, normal
 *    turn < decimate_turn_deg, moved triangles keeping at least 0.7 times their
 *    vertices' sample distance from every sample; then (1) again;
 *  - edge flips (between the passes) of an edge of exactly two triangles of the same
 *    two cells, off box edges, when the smallest angle grows, the surface turns by at
 *    most max_normal_turn_deg and the new edge does not exist yet.
 * Every collapse is made only if:
 *  - features are kept: b lies on every box plane a lies on; a vertex on a feature line
 *    (an edge of >= 3 triangles, or on a box edge) moves only along it; a feature corner
 *    (>= 3 or 1 feature edges, >= 4 cells around it, a box corner) never moves;
 *  - every cell surface (the outside, label -1, counts as a cell) satisfies the link
 *    condition of the edge ab, and contains ab if it contains both a and b;
 *  - every moved triangle stays non-degenerate (exact), turns its normal within the
 *    pass's bound and duplicates no triangle;
 *  - no moved triangle (nor a face of the tetrahedron it sweeps) meets a component
 *    triangle, no component vertex and no other complex vertex lies in the swept
 *    tetrahedron, and no moved triangle intersects another complex triangle
 *    improperly (exact tests). Flips are checked the same way.
 * So each cell stays a closed, outward, embedded 2-manifold containing its component,
 * and the cells still partition the box (sum of cell_volume = box volume).
 * Afterwards unreferenced vertices are dropped (V renumbered in increasing old order,
 * triangles keep their order and labels) and cell_first / cell_tris / cell_flip /
 * cell_volume are rebuilt. sites, site_label, box, spacing are unchanged.
 * Deterministic. O(n log n) for bounded vertex degrees. */

typedef struct svam_cells_clean_options {
    size_t struct_size;         /* = sizeof(svam_cells_clean_options); set by _init */
    double min_edge;            /* delta: collapse edges shorter than this;
                                   0 = 0.2 * cells->spacing */
    double max_normal_turn_deg; /* largest normal change of a moved triangle; 0 = 30 */
    double decimate_turn_deg;   /* decimation: edges of ANY length are collapsed too when
                                   every moved triangle turns by less than this (flat
                                   parts of the walls, far from the components: their long
                                   thin facets are what makes TetGen's quality refinement
                                   slow); 0 = 10; < 0: no decimation */
} svam_cells_clean_options;

void svam_cells_clean_options_init(svam_cells_clean_options *o);

typedef struct svam_cells_clean_report {
    size_t struct_size;         /* = sizeof(svam_cells_clean_report); set by the call */
    size_t collapsed_edges;
    size_t removed_triangles;   /* nt before - nt after */
    size_t removed_vertices;    /* nv before - nv after (incl. unreferenced ones) */
    double min_edge_before, min_edge_after; /* shortest edge of the complex */
    size_t short_edges_left;    /* distinct edges shorter than delta whose collapse was
                                   refused */
    size_t flipped_edges;       /* edge flips made (see above) */
} svam_cells_clean_report;

/* In place: collapse the short edges of cells' interface complex (see above).
 * components: #ncomp, the meshes the cells were built from (ncomp == cells->ncomp).
 * opt, rep may be NULL. On failure *cells is unchanged.
 * Errors: SVAM_E_INVALID_ARG (NULL, ncomp mismatch, bad options, index out of range),
 * SVAM_E_LIMIT, SVAM_E_NOMEM, SVAM_E_CANCELLED (progress stage "clean"). */
svam_status svam_cells_clean(svam_ctx *ctx, svam_cells *cells, const svam_mesh *components,
                             size_t ncomp, const svam_cells_clean_options *opt,
                             svam_cells_clean_report *rep);

/* ---- end of cleaning ---------------------------------------------------------------- */

#ifdef __cplusplus
}
#endif
#endif
