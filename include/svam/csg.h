/* svam/csg.h — exact Boolean operations (union, intersection, difference) of closed,
 * oriented, 2-manifold triangle meshes.
 *
 * How it works (and what "exact" means here):
 *   1. Both inputs are snapped to one common integer grid: a power-of-two step chosen so
 *      that the combined bounding box spans at most SVAM_CSG_GRID_SPAN (2^17 − 4) steps
 *      per axis (or the step you give, rounded down to a power of two). The step used
 *      is reported. Snapping is the only approximation of the input: features smaller
 *      than a step may vanish.
 *   2. Every face becomes a plane with integer coefficients; every new vertex is kept
 *      implicitly as the intersection of three such planes (plane-based geometry). Each
 *      triangle is cut by the planes of the other mesh's triangles that meet it (a small
 *      binary space partition per triangle), every sign decided exactly (floating-point
 *      filter, then multiword integer arithmetic). No epsilon decides any topology.
 *   3. Each fragment is classified by exact, symbolically perturbed ray casts (the winding
 *      numbers of A and of B just in front of and just behind the fragment), which treat
 *      coplanar and coincident faces, touching shells and nested shells alike. Where
 *      faces coincide (also faces of one input that snapping put on one plane: sheets of
 *      nested shells closer than a step), one copy bounds the result.
 *   4. Kept fragments are welded by exact vertex identity, T-junctions are resolved
 *      exactly, and the polygons triangulated. Coordinates are rounded to doubles only at
 *      the very end (to a fixed-point lattice 2^-35 steps fine or so), and the rounded
 *      mesh is checked: every directed edge once with its reverse once (closed, oriented,
 *      2-manifold), and every triangle with a rounded (new) vertex tested exactly for
 *      degeneracy and against every triangle near it (svam_tri_tri_improper). Triangles
 *      whose corners are all snapped input vertices are pieces of input triangles: two
 *      such are tested when neither input triangle's plane separates the other (pieces of
 *      A and B that only touch, edge on edge, are not cut by each other's planes). If the check fails, the Boolean is redone once with a thorough
 *      search for self-intersections that snapping may have created inside an input;
 *      if it still fails the call returns SVAM_E_INTERNAL rather than a broken mesh.
 *   Snapping can fold tiny or thin triangles and make touching parts of one input cross:
 *   such triangles (height under 4 steps, or reaching into a neighbour) are split by each
 *   other's planes too, so the winding numbers resolve them.
 *
 * Determinism and threads: the same inputs give the same output bit for bit (no pointer
 * or hash order leaks); no global state; one ctx per thread.
 *
 * Cost: O((n + k) log n) for n input triangles and k intersecting pairs, memory about
 * 0.5 KB per input triangle at the peak. Measured on a shared, heavily loaded 2-core
 * machine (bench/csg_bench, CPU seconds): a 100k-triangle sphere ∩ a box 0.3 s; ten
 * nested 20k-triangle sphere shells ∩ a box cutting all of them 0.8 s (76k output
 * triangles).
 *
 * Inputs: each mesh must be a closed, consistently oriented solid with outward
 * (counter-clockwise seen from outside) triangles; nested shells (holes, layered shells)
 * are fine, and so are shells touching each other at vertices, along edges or over whole
 * faces (coincident opposite faces inside one input merge away). Vertices are welded by
 * exact position first (STL triangle soups are fine). With check_inputs set, an input with
 * an edge that is open (used once), used an odd or unbalanced number of times, or that is
 * inside out (negative volume) is refused (SVAM_E_BAD_MESH naming the edge and "A"/"B").
 * Self-intersection of the inputs is not tested (costly); a self-intersecting input is
 * taken as its winding-number interior (winding > 0).
 *
 * The result is a regularised Boolean: zero-thickness parts (two solids touching along a
 * face) disappear. Where the result touches itself along an edge or at a vertex (two cubes
 * sharing only an edge, united), the mesh keeps separate copies of those vertices so it
 * stays 2-manifold.
 */
#ifndef SVAM_CSG_H
#define SVAM_CSG_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum svam_csg_op {
    SVAM_CSG_UNION,        /* A ∪ B */
    SVAM_CSG_INTERSECTION, /* A ∩ B */
    SVAM_CSG_DIFFERENCE    /* A − B */
} svam_csg_op;

typedef struct svam_csg_options {
    size_t struct_size; /* = sizeof(svam_csg_options); set by svam_csg_options_init */
    double grid_step;   /* snapping step in model units; 0 (default) = automatic:
                           svam_csg_grid_step of the combined bounding box's largest side.
                           A given step is rounded down to a power of two; if it gives more
                           than SVAM_CSG_GRID_SPAN steps across that box: SVAM_E_LIMIT. */
    int check_inputs;   /* default 1: refuse open / non-manifold / misoriented inputs */
    int float_output;   /* default 0. 1: round the result to a lattice whose every point is
                           a float32 (24-bit significand), so that writing it as binary STL
                           changes nothing; the final check then holds for the floats. */
} svam_csg_options;

/* Most grid steps across the combined bounding box, per axis: 2^17 − 4 (exact arithmetic
 * in doubles needs coordinates within ±2^16, with slack for centring and rounding). */
#define SVAM_CSG_GRID_SPAN 131068

/* The automatic snapping step for inputs whose bounding box has largest side `extent`:
 * the smallest power of two giving at most SVAM_CSG_GRID_SPAN steps across it. 0 for
 * an extent that is 0, negative or not finite. Callers that clip several meshes against
 * one grid (as svam_generate does) pass it as grid_step for the box of all of them. */
double svam_csg_grid_step(double extent);

/* *volume: the volume of m (closed, outward; svam_mesh_volume) once every coordinate x
 * is moved to the Boolean's grid, the nearest multiple step·floor(x/step + 1/2) (the
 * origin the Boolean centres its integers on is itself a multiple of step, so it moves
 * no vertex differently): the volume a result's faces on m's faces enclose. step > 0, as
 * the Boolean used it (see svam_csg_result.grid_step_used or svam_csg_grid_step); 0 or
 * less gives m's own volume. m is borrowed. Errors: SVAM_E_NOMEM (a copy of the
 * vertices). */
svam_status svam_csg_snapped_volume(svam_ctx *ctx, const svam_mesh *m, double step,
                                    double *volume);

/* Defaults: automatic step, inputs checked. */
void svam_csg_options_init(svam_csg_options *opt);

typedef struct svam_csg_result {
    svam_mesh mesh;       /* the result, outward CCW triangles; may be empty (nt == 0) */
    uint8_t *tri_source;  /* #nt: 0 = the triangle lies on a face of A, 1 = of B */
    uint32_t *tri_face;   /* #nt: index of that input triangle in its mesh */
    double grid_step_used;/* the snapping step actually used */
} svam_csg_result;

/* out = a op b. opt may be NULL (defaults). On success out owns its arrays (release with
 * svam_csg_result_free); on failure out is zeroed and nothing is leaked.
 * Errors: SVAM_E_INVALID_ARG (NULL, bad op, non-finite coordinate, bad index),
 * SVAM_E_BAD_MESH (input not a closed oriented manifold), SVAM_E_LIMIT (grid_step too
 * fine), SVAM_E_NOMEM, SVAM_E_CANCELLED (progress callback), SVAM_E_INTERNAL (the result
 * failed its own exact check — please report the inputs). */
svam_status svam_csg_boolean(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b,
                             svam_csg_op op, const svam_csg_options *opt,
                             svam_csg_result *out);

/* Free out's arrays and zero it. NULL-safe. */
void svam_csg_result_free(svam_ctx *ctx, svam_csg_result *out);


/* ---- Self-union: one valid solid from overlapping or self-crossing shells ------------
 * CAD and ECAD exports often put several closed shells in one file that overlap or touch
 * (a LED's lens and body, a part's pins through its body), and scans or bad exports have
 * a shell crossing itself. svam_csg_self_union returns the solid such a mesh encloses,
 * {points of winding number > 0}, as a valid solid, by exact Booleans: the shells are
 * split into classes of shells that do not cross each other (a greedy colouring of the
 * graph of crossing shells: two classes for a body and its pins, one Boolean), and the
 * classes are united in turn; shells crossing themselves are first united with
 * themselves (the Boolean of a mesh with itself cuts every triangle by every triangle
 * crossing it; coincident copies merge). Cost: that of the Booleans, plus the exact
 * self-intersection test of the diagnosis.
 * Shells must face outward where they do not cross others (svam_mesh_repair with
 * SVAM_REPAIR_OUTWARD | SVAM_REPAIR_UNION orients crossing shells as solids of their
 * own). A mesh that already is a valid solid comes back unchanged (copied, not snapped);
 * otherwise the snapping of svam_csg_boolean applies (vertices move by at most half a
 * grid step, at most 2^-18 of the bounding box). */
typedef struct svam_csg_union_report {
    size_t struct_size;     /* = sizeof(svam_csg_union_report) */
    int united;             /* 1 when the Boolean ran (the mesh was not a valid solid) */
    size_t shells_before, shells_after;
    size_t crossing_pairs;  /* improperly intersecting triangle pairs before (exact) */
    double volume_before;   /* signed volume of the input (overlaps counted twice) */
    double volume_after;    /* volume of the united solid */
    double grid_step_used;  /* the Boolean's snapping step (0 when it did not run) */
} svam_csg_union_report;

void svam_csg_union_report_init(svam_csg_union_report *rep);

/* out = the solid m encloses (a new mesh; free with svam_mesh_free). opt may be NULL
 * (defaults; check_inputs is always on). rep may be NULL. On failure *out is zeroed.
 * Where the united solid touches itself at single points, each sheet there but one gets
 * a vertex of its own (svam_mesh_separate_touching_sheets).
 * Errors: SVAM_E_BAD_MESH (open, misoriented or degenerate input: the message names the
 * first defect; a mesh enclosing no volume; or a united solid touching itself along an
 * edge, which no 2-manifold can), those of svam_csg_boolean, SVAM_E_INTERNAL (the result
 * failed its exact check otherwise: please report the input). */
svam_status svam_csg_self_union(svam_ctx *ctx, const svam_mesh *m, const svam_csg_options *opt,
                                svam_mesh *out, svam_csg_union_report *rep);

#ifdef __cplusplus
}
#endif
#endif
