/* svam/mesh.h — the triangle-mesh core: bounding box, signed volume, diagnosis
 * (closed, manifold, oriented, outward, self-intersections) and the repairs a user asks for.
 *
 * The mesh type is svam_mesh of svam/common.h: V is #nv×3 doubles, T is #nt×3 uint32,
 * triangles counter-clockwise seen from outside (right-hand normal points out).
 *
 * How the diagnosis sees a mesh:
 *   - Vertices are first welded by EXACT coordinate equality (0.0 == -0.0); every count
 *     below is about the welded mesh. Indices this module reports (first offending edge,
 *     vertex, triangle) are indices into the caller's arrays: for a welded vertex, the
 *     smallest input index with those coordinates.
 *   - A triangle with a repeated (welded) vertex is "combinatorially degenerate": it is
 *     counted in degenerate_triangles and otherwise ignored (it has no edges, joins no
 *     shell). A triangle with three distinct but collinear vertices (zero area, decided
 *     exactly) is also counted as degenerate, but it keeps its edges, since it may be
 *     what closes the surface; it is skipped by the self-intersection test.
 *   - An edge is an unordered pair of welded vertices; its uses are the triangles that
 *     have it. Used once: boundary. More than twice: non-manifold. Twice in the same
 *     direction: misoriented.
 *   - A vertex is non-manifold when the triangles around it form more than one fan
 *     (groups of triangles joined through edges at that vertex), e.g. two cubes touching
 *     at a corner. Vertices of a non-manifold EDGE are not counted here unless they also
 *     have several fans.
 *   - Shells are the connected components of triangles joined by shared edges.
 *   - Sign conventions: volume is Σ det[a, b, c]/6 over the triangles, positive for a
 *     closed surface whose triangles are counter-clockwise seen from outside.
 *
 * Preconditions of every function here: coordinates are finite, indices < nv (both are
 * checked: SVAM_E_INVALID_ARG with the offending triangle/vertex named).
 */
#ifndef SVAM_MESH_H
#define SVAM_MESH_H

#include "svam/common.h"
#include "svam/predicates.h"

#ifdef __cplusplus
extern "C" {
#endif

/* "No such element" in the first-offender fields of svam_mesh_report. */
#define SVAM_NONE UINT32_MAX

/* Axis-aligned bounding box of the vertices that triangles use, as
 * {xmin, ymin, zmin, xmax, ymax, zmax}. With no triangles: all six zero. */
void svam_mesh_bbox(const svam_mesh *m, double bbox[6]);

/* Signed volume Σ det[a, b, c]/6 over the triangles (about the origin; see the sign
 * convention above). The sum of the determinants is EXACT, rounded once (then divided by
 * 6), so it does not depend on triangle order, position or cancellation, when every
 * coordinate is 0 or of magnitude within 2^-300..2^300; otherwise Neumaier-compensated
 * terms about the bbox centre. Meaningful for closed meshes (for open ones it depends on
 * the origin). About 0.4 s per million triangles. */
double svam_mesh_volume(const svam_mesh *m);

/* Generalised winding number of the closed mesh m at p: the sum of the solid angles of
 * its triangles seen from p over 4π (Van Oosterom & Strackee). 1 inside an outward solid,
 * 0 outside, fractional only for points on the surface or for open meshes. Floating point
 * (not exact): for classification away from the surface. O(#T). */
double svam_mesh_winding_number(const svam_mesh *m, const double p[3]);

typedef struct svam_diagnose_options {
    size_t struct_size;           /* = sizeof(svam_diagnose_options); set by _init */
    int skip_self_intersections;  /* nonzero: do not run the (expensive) intersection test;
                                     report.self_intersections_tested is then 0 */
} svam_diagnose_options;

/* Defaults: everything tested. */
void svam_diagnose_options_init(svam_diagnose_options *opt);

typedef struct svam_mesh_report {
    size_t struct_size;           /* = sizeof(svam_mesh_report); set by diagnose */
    size_t triangles;             /* nt of the input */
    size_t vertices;              /* distinct vertex positions (exact weld) among all nv */
    size_t unreferenced_vertices; /* distinct positions no triangle uses (not a defect) */
    size_t boundary_edges;        /* edges used once */
    size_t nonmanifold_edges;     /* edges used more than twice */
    size_t misoriented_edges;     /* edges used twice in the same direction */
    size_t nonmanifold_vertices;  /* vertices with more than one fan */
    size_t degenerate_triangles;  /* repeated vertex, or three collinear vertices (exact) */
    size_t duplicate_triangles;   /* triangles whose vertex set equals an earlier one's */
    size_t self_intersections;    /* improperly intersecting pairs of non-degenerate
                                     triangles (exact): pairs that meet anywhere except in
                                     the vertices/edge they share */
    int self_intersections_tested;/* 1 if self_intersections was computed */
    size_t shells;                /* connected components (see above) */
    int closed;                   /* at least one triangle and no boundary edge */
    int oriented;                 /* no misoriented edge */
    int outward;                  /* every shell closed and consistently oriented, and each
                                     shell's signed volume has the sign its nesting calls
                                     for: positive when inside an even number of the other
                                     shells (exact ray parity), negative when odd. */
    double volume;                /* signed volume, as svam_mesh_volume */
    double bbox[6];               /* svam_mesh_bbox */
    /* First offenders (input indices, SVAM_NONE when there is none). "First" is in a
     * deterministic order: edges by welded vertex ids, triangles by index. */
    uint32_t first_boundary_edge[2];
    uint32_t first_nonmanifold_edge[2];
    uint32_t first_misoriented_edge[2];
    uint32_t first_nonmanifold_vertex;
    uint32_t first_degenerate_triangle;
    uint32_t first_duplicate_triangle[2];  /* [earlier, later] */
    uint32_t first_intersecting_pair[2];   /* smallest pair (i < j) in (i, j) order */
    uint32_t first_inverted_shell_triangle;/* a triangle of the first shell whose volume
                                              has the wrong sign */
} svam_mesh_report;

/* Diagnose m. opt may be NULL (defaults). On failure *out is zeroed.
 * Cost: O(T) sorting and union-find plus the exact volume (under a second per million
 * triangles), then the intersection test: a BVH over the triangles' boxes, cheap exact
 * certificates (disjoint coordinate-plane projections) for most overlapping pairs and the
 * full exact test for the rest; about 2 s of one core for a million-triangle sphere or a
 * million-triangle flat tilted grid. A vertex of valence d still yields d²/2 box pairs.
 * Progress goes to ctx->progress (stages "diagnose", "self-intersections"); a nonzero
 * return cancels (SVAM_E_CANCELLED).
 * Errors: SVAM_E_INVALID_ARG (index out of range, non-finite coordinate, too many
 * vertices for uint32 ids), SVAM_E_NOMEM, SVAM_E_CANCELLED. */
svam_status svam_mesh_diagnose(svam_ctx *ctx, const svam_mesh *m,
                               const svam_diagnose_options *opt, svam_mesh_report *out);

/* 1 when the report describes a valid solid: closed, oriented, outward, no non-manifold
 * edge or vertex, no degenerate or duplicate triangle, and (if tested) no
 * self-intersection. */
int svam_mesh_report_is_solid(const svam_mesh_report *r);

/* Write the first defect of r as a one-line message (e.g. "4 boundary edges, the mesh is
 * open (first: vertices 10-11)") into buf (always NUL-terminated; truncated to size).
 * "valid solid" when there is none. */
void svam_mesh_report_describe(const svam_mesh_report *r, char *buf, size_t size);

/* Diagnose m (with the self-intersection test) and return SVAM_OK if it is a valid solid,
 * else SVAM_E_BAD_MESH with a message prefixed by what, e.g.
 * "component 2 (relay.stl): 4 boundary edges, the mesh is open (first: vertices 10-11)".
 * what may be NULL ("mesh"). */
svam_status svam_mesh_require_solid(svam_ctx *ctx, const svam_mesh *m, const char *what);

/* ---- Repairs -------------------------------------------------------------------------
 * Applied in this order, each only when its flag is set (docs/repair.md says why):
 *   weld, weld near (or auto), T-junctions, repeated-vertex triangles and duplicates,
 *   holes, zero-area triangles (flip / collapse), orient, outward, unused vertices.
 * Nothing is done silently: every change is counted in svam_repair_report (and logged
 * through ctx->log at level 0). No step deletes a triangle that bounds anything: the
 * triangles dropped are those with a repeated vertex (they have no edge the diagnosis
 * counts) and exact duplicates, so a closed mesh stays closed.
 * Self-intersections and overlapping shells are resolved by the exact Boolean, which sits
 * above this module: svam_csg_self_union (svam/csg.h), after svam_mesh_repair. */
enum {
    SVAM_REPAIR_WELD = 1u << 0,        /* merge vertices with identical coordinates */
    SVAM_REPAIR_WELD_NEAR = 1u << 1,   /* merge vertices closer than the weld tolerance
                                          (weld_tolerance, or automatic when it is 0:
                                          weld_fraction × the median edge length;
                                          Euclidean, transitively: clusters linked by
                                          such pairs); a cluster keeps the coordinates of
                                          its smallest-index vertex. Refused (SVAM_E_BAD_MESH,
                                          nothing returned) when the triangles it would
                                          collapse hold more than 1% of the surface's
                                          area (needles and slivers hold next to none),
                                          or it would chain vertices more than twice the
                                          tolerance apart into one: the tolerance is then
                                          larger than features of the mesh, not a hair. */
    SVAM_REPAIR_DEGENERATE = 1u << 2,  /* drop triangles with a repeated vertex (after the
                                          welds); a zero-area triangle with three distinct
                                          collinear vertices (exactly, or up to rounding:
                                          smallest height at most 1e-8 of the longest edge
                                          or flat_tolerance, which TetGen's tolerance takes
                                          as degenerate) is removed by flipping
                                          its longest edge with the neighbour across it
                                          (the two new triangles tile the neighbour
                                          exactly: the surface does not move) or, where no
                                          flip is allowed, by collapsing its shortest edge
                                          under the link condition (no triangle may flatten
                                          or turn over). Deleted only when it bounds
                                          nothing: none of its edges is used exactly twice
                                          (a stray sliver on a closed surface). A triangle
                                          folded flat back onto its neighbour (the
                                          neighbour's apex inside it, as close to its
                                          plane) has the shared edge flipped. */
    SVAM_REPAIR_DUPLICATES = 1u << 3,  /* drop triangles whose vertex set repeats an
                                          earlier triangle's (the first one is kept) */
    SVAM_REPAIR_ORIENT = 1u << 4,      /* make each shell consistently oriented: breadth-
                                          first over edges used exactly twice, starting from
                                          the shell's lowest-index triangle, which keeps its
                                          orientation */
    SVAM_REPAIR_OUTWARD = 1u << 5,     /* flip closed shells whose signed volume has the
                                          wrong sign for their nesting (outer shells
                                          positive, a shell inside an odd number of others
                                          negative); with SVAM_REPAIR_UNION, a shell that
                                          crosses another (exact) is taken as a solid of its
                                          own: positive */
    SVAM_REPAIR_UNREFERENCED = 1u << 6,/* drop vertices no triangle uses (renumbering
                                          keeps the order of the rest) */
    SVAM_REPAIR_TJUNCTIONS = 1u << 7,  /* split a boundary edge where a boundary vertex
                                          lies within the weld tolerance of its interior
                                          (the tolerance of SVAM_REPAIR_WELD_NEAR; when it
                                          is automatic and edges stay open, again at 10
                                          and 30 times it: cracks between two
                                          tessellations of one curved CAD edge are as wide
                                          as the chords' sagitta). Only boundary edges are
                                          split, at boundary vertices; nothing moves. */
    SVAM_REPAIR_HOLES = 1u << 8,       /* close boundary loops of at most max_hole_edges
                                          edges by the triangulation of the loop with the
                                          smallest largest dihedral angle, then smallest
                                          area (Liepa 2003), or failing its check the
                                          smallest area; each new triangle tested exactly
                                          (non-degenerate, crossing no triangle of the mesh
                                          nor of the fill; with SVAM_REPAIR_UNION a fill
                                          may cross the rest of the mesh, which the
                                          self-union then resolves). Larger or failing
                                          holes stay. */
    SVAM_REPAIR_UNION = 1u << 9,       /* the caller will unite the shells with
                                          svam_csg_self_union: changes only OUTWARD (above) */
    SVAM_REPAIR_ALL = 0x3FFu & ~(1u << 1) & ~(1u << 9) /* everything except near welding
                                          and union */
};

typedef struct svam_repair_options {
    size_t struct_size;     /* = sizeof(svam_repair_options); set by _init */
    unsigned flags;         /* SVAM_REPAIR_* ; default 0 (a plain copy) */
    double weld_tolerance;  /* for SVAM_REPAIR_WELD_NEAR / _TJUNCTIONS: >= 0 and finite;
                               default 0 = automatic (weld_fraction × median edge) */
    double weld_fraction;   /* the automatic tolerance as a fraction of the median edge
                               length of the (exactly welded) mesh; in (0, 0.5]; 1e-3 */
    size_t max_hole_edges;  /* SVAM_REPAIR_HOLES fills loops of at most this many edges
                               (>= 3); default 100; at most 1000 (the
                               triangulation takes O(n^3) time, O(n^2) memory) */
    /* since 0.3 */
    double flat_tolerance;  /* SVAM_REPAIR_DEGENERATE also takes a triangle whose smallest
                               height is at most this (absolute, >= 0 and finite) as
                               zero-area, and a folded pair whose apex lies this close to
                               the other's plane as a fold; default 0: only the relative
                               bound (1e-8 of the triangle's longest edge, TetGen's) */
} svam_repair_options;

void svam_repair_options_init(svam_repair_options *opt);

/* One boundary loop met by SVAM_REPAIR_HOLES. */
typedef struct svam_repair_hole {
    size_t edges;           /* edges of the loop */
    double area;            /* area of the triangles added (0 when not filled) */
    uint32_t first_vertex;  /* a vertex of the loop (index into the repaired mesh's input,
                               i.e. the caller's vertex array when no weld renumbered) */
    int filled;             /* 1 filled; 0 larger than max_hole_edges; -1 every
                               triangulation tried crossed the mesh or itself */
} svam_repair_hole;

#define SVAM_REPAIR_MAX_HOLES 32

typedef struct svam_repair_report {
    size_t struct_size;              /* = sizeof(svam_repair_report) */
    size_t vertices_welded;          /* vertices removed by the exact weld */
    size_t vertices_welded_near;     /* vertices removed by the near weld */
    size_t degenerate_removed;       /* triangles dropped for a repeated vertex, and
                                        stray zero-area ones bounding nothing */
    size_t duplicates_removed;       /* triangles dropped as duplicates */
    size_t triangles_flipped;        /* triangles flipped to make shells consistent */
    size_t shells_nonorientable;     /* shells where no consistent orientation exists
                                        (e.g. a Möbius strip); left as found */
    size_t shells_flipped;           /* closed shells flipped to face outward */
    size_t shells_outward_skipped;   /* shells the outward repair had to leave as they
                                        are: open, not consistently oriented or of zero
                                        volume (their inside is not defined) */
    size_t unreferenced_removed;     /* vertices dropped as unused */
    /* since 0.2 */
    double weld_tolerance_used;      /* tolerance of the near weld / T-junctions (0: none) */
    size_t tjunctions_split;         /* edges split at a vertex lying on them */
    double tjunction_tolerance_used; /* the largest tolerance the splits used */
    size_t degenerate_flipped;       /* zero-area triangles removed by an edge flip */
    size_t degenerate_collapsed;     /* zero-area triangles removed by an edge collapse */
    size_t degenerate_left;          /* zero-area triangles neither could remove */
    size_t holes_found;              /* boundary loops met by SVAM_REPAIR_HOLES */
    size_t holes_filled;             /* of them, closed */
    size_t hole_triangles_added;
    double hole_area_added;          /* total area of the triangles added */
    size_t largest_hole_left;        /* edges of the largest loop left open (0: none) */
    size_t holes_too_large;          /* loops left open for having over max_hole_edges */
    size_t holes_crossing;           /* loops filled crossing the mesh (SVAM_REPAIR_UNION) */
    size_t shells_crossing;          /* shells crossing another, oriented as solids of
                                        their own (SVAM_REPAIR_UNION) */
    size_t nholes_listed;            /* entries of hole[] used (the first loops met) */
    svam_repair_hole hole[SVAM_REPAIR_MAX_HOLES];
} svam_repair_report;

/* Repair in into *out (a new mesh owned by the caller; free with svam_mesh_free). in is
 * not modified. rep may be NULL. Triangle order is kept (minus dropped triangles; split
 * and filled ones are appended); vertex order is kept (minus merged/dropped vertices).
 * On failure *out and *rep are zeroed.
 * Errors: SVAM_E_INVALID_ARG (bad option or mesh), SVAM_E_BAD_MESH (a near weld refused,
 * see SVAM_REPAIR_WELD_NEAR; the message gives the tolerance and what it would collapse),
 * SVAM_E_NOMEM. */
svam_status svam_mesh_repair(svam_ctx *ctx, const svam_mesh *in, const svam_repair_options *opt,
                             svam_mesh *out, svam_repair_report *rep);

/* One line per step that did something ("welded 3 vertices within 0.0012 (auto) ...;
 * filled 2 holes (12, 40 edges; area 0.031)"), or "nothing to repair", into buf (always
 * NUL-terminated, truncated to size). */
void svam_repair_report_describe(const svam_repair_report *r, char *buf, size_t size);

/* ---- Rounding to float32 ------------------------------------------------------------ */

typedef struct svam_round_report {
    size_t struct_size;    /* = sizeof(svam_round_report); set by svam_round_report_init
                              (a smaller size from an older header gets that prefix) */
    size_t edges_collapsed;/* edges collapsed to undo folds and degeneracies of the rounding */
    size_t passes;         /* check-and-repair passes made (1 = the rounding broke nothing) */
    size_t sheets_separated;/* sheets that touched another at a single point and were
                               given a vertex of their own, 4 float ulps off it */
    size_t edge_copies_moved;/* vertices of sheets that touched another of their solid
                               along edges, kept apart and moved 4 (or 16) float ulps
                               into their own solid */
    size_t vertices_nudged; /* vertices whose rounding turned a triangle over (a flat
                               sliver), moved to a neighbouring float point instead */
} svam_round_report;

/* Zero a report and set struct_size. */
void svam_round_report_init(svam_round_report *rep);

/* Round the n meshes' coordinates to the nearest float32 (what binary STL stores) so that
 * each stays what it was: closed, oriented, 2-manifold and free of self-intersections.
 * Where rounding folds a needle triangle over its neighbour or flattens one, the shortest
 * edge of the triangle is collapsed (under the link condition, so the topology is kept;
 * and only where the surface moves by at most 1e-5 of the bounding box diagonal), then
 * the triangles around each collapse are tested again exactly against all triangles near
 * them, until none is left (at most 12 passes); a last exact diagnosis of the topology
 * (closed, manifold, oriented, outward, no degenerate or duplicate triangle) confirms.
 * Before that, where sheets touch at a single point (coincident vertices of separate fans,
 * as a Boolean leaves where snapping put the tip of one surface onto another), every
 * sheet there but the flattest gets a vertex of its own 4 float ulps along its normal, to
 * the side (tested exactly) where it crosses nothing. Where a mesh touches itself along
 * edges (a chain of them), with a vertex copy per sheet as the exact Boolean leaves it
 * (svam/csg.h), the copies stay separate vertices and all but one (the one whose faces the
 * other meshes share most) move 4, 16 or 64 float ulps into their own solid: strictly
 * behind every triangle around them where some direction allows it (then the sheet only
 * retreats), else any such move that turns no triangle and, tested exactly, crosses none
 * of that mesh's triangles there (it may then overlap a solid sharing those faces by as
 * many ulps). The meshes are rounded together: vertices with the same
 * coordinates in several meshes are one vertex, collapsed in all of them alike, so
 * surfaces two solids share stay identical (but where a copy at an edge contact moved:
 * there a gap of those few ulps opens) and they cannot overlap.
 * Precondition: each mesh is a solid (svam_mesh_report_is_solid) but for sheets touching
 * at points or, with vertex copies of their own, along edges; coordinates finite and
 * within float range. A vertex moves by at most half a float ulp (4.5 at a point where
 * sheets touched, 64.5 at an edge contact), plus the length of the (tiny) edges collapsed
 * into it.
 * On success each meshes[k] is replaced by a new mesh (the old arrays are freed; vertices
 * renumbered, unused ones dropped; triangle order kept minus the collapsed ones).
 * On failure the meshes are untouched. rep may be NULL.
 * Errors: SVAM_E_INVALID_ARG, SVAM_E_NOMEM, SVAM_E_CANCELLED, SVAM_E_GEOMETRY (defects
 * remain after the passes; the message says which). */
svam_status svam_mesh_round_float32(svam_ctx *ctx, svam_mesh *meshes, size_t n,
                                    svam_round_report *rep);

/* The same without the rounding, for meshes kept in doubles: sheets touching at single
 * points get their own vertices (4 double ulps along the sheet's normal, the side tested
 * exactly), copies at edge contacts move 4 to 64 double ulps as above, then the exact check and, if it finds a defect, the same collapses. A mesh
 * with no touching sheets comes back with the same triangles and coordinates (unused
 * vertices dropped, exact duplicates merged). Same contract and errors as
 * svam_mesh_round_float32 (the message starts "separating touching sheets"). */
svam_status svam_mesh_separate_touching_sheets(svam_ctx *ctx, svam_mesh *meshes, size_t n,
                                               svam_round_report *rep);

#ifdef __cplusplus
}
#endif
#endif
