/* svam/tet.h — tetrahedral meshes of piecewise linear complexes with TetGen 1.5, run
 * behind a C shim and, by default, isolated in a child process.
 *
 * TetGen (Hang Si, AGPL-3.0; Debian libtet1.5-dev) is the only C++ and the only
 * third-party code svam links. In library mode it frees memory twice and crashes on
 * some errors, aborts on assertions for degenerate input, and "succeeds" with 0 tets on
 * an open surface. This module therefore
 *   1. validates the input exactly before TetGen sees it: finite coordinates, indices in
 *      range, at least 4 non-coplanar points, no degenerate or duplicate facets, no
 *      duplicate vertices, every facet edge shared by at least two facets (the surface
 *      is closed; internal interface facets may meet along an edge in any number), no
 *      two facets intersecting except in a shared vertex or edge (exact predicates),
 *      no vertex outside every facet lying on one, hole and region points neither on
 *      a facet nor outside (see svam_tet_mesh_plc);
 *   2. runs TetGen in a forked child process that sends the mesh back through a pipe,
 *      so that a crash, an abort or a runaway refinement cannot take the caller down
 *      (it becomes SVAM_E_TETGEN or SVAM_E_LIMIT with a message, including TetGen's own
 *      last line of output when it printed one);
 *   3. treats an empty result (0 tets) as an error.
 *
 * When svam is built without TetGen every function here exists and returns
 * SVAM_E_UNSUPPORTED (svam_tet_available() says which).
 *
 * Output (svam_tetmesh, see common.h), all arrays allocated through ctx's allocator
 * and owned by the caller (release with svam_tetmesh_free):
 *   V       #nv×3 doubles: the input vertices first, unchanged and in input order
 *           (input indices stay valid), then the Steiner points TetGen added. Input
 *           vertices in no tet (a free vertex outside the domain or in a hole, a
 *           repeated Delaunay point) stay in V, unreferenced;
 *   T       #nt×4 uint32, every tet positively oriented: det[b−a, c−a, d−a] > 0;
 *   region  #nt int32 region attribute of each tet (always allocated; see regions);
 *   F       #nf×3 uint32: every face lying on an input facet, each once: the domain
 *           boundary (outer surface and hole surfaces) AND faces on internal facets
 *           (interfaces between regions). Boundary faces are oriented with the
 *           right-hand normal pointing out of the meshed domain; an internal face is
 *           oriented out of its adjacent tet with the smaller region attribute (then
 *           the smaller tet index).
 *   fmarker #nf int32: the marker of the input facet the face lies on (0 when the
 *           input gave no markers).
 *   N       #nt×4 uint32: TetGen's neighbour table (-n), checked: N[4t+i] is the tet
 *           across the face of t opposite its vertex i (internal facets do not stop
 *           it), UINT32_MAX on the domain boundary; each relation is symmetric with the
 *           same three vertices on both sides. It serves as svam_layers_options'
 *           neighbors.
 * For svam_tet_delaunay, F is the convex hull (outward) with fmarker 0 and region is 0.
 *
 * Thread safety: reentrant; fork() duplicates only the calling thread, and the child
 * only runs TetGen and writes to its pipe before _exit(), so hosts with other threads
 * (Blender) are safe as long as they do not hold the C library's malloc lock across
 * fork, which glibc prevents (an allocator that takes no lock around fork, such as GCC
 * 12's AddressSanitizer, can leave the child waiting on a lock another thread held:
 * max_seconds then ends the wait). Mesh size is bounded by max_tets.
 */
#ifndef SVAM_TET_H
#define SVAM_TET_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A piecewise linear complex. Every array is owned by the caller and only read.
 *   V        #nv×3 doubles, vertex coordinates (finite).
 *            Vertices in no facet are allowed: inside the domain they become mesh
 *            vertices (a way to ask for a finer mesh somewhere).
 *   T        #nt×3 uint32, triangular facets (0-based indices into V; any orientation:
 *            internal facets have no inside). Every edge of a facet must be an edge
 *            of at least one other facet (closed surface; an interface edge where
 *            three or more facets meet is allowed).
 *   marker   #nt int32 facet markers, or NULL for all 0. TetGen's face markers come
 *            back in out->fmarker.
 *   holes    #nholes×3 doubles: one point strictly inside each hole (a closed cavity
 *            of the domain: a component in the SVAM). TetGen removes every tet it can
 *            reach from the point without crossing a facet. May be NULL if nholes = 0.
 *   regions  #nregions×5 doubles: x, y, z (a point strictly inside the region),
 *            attribute (an integer value, |a| < 2^31) and maximum tet volume in the
 *            region (<= 0: no region-specific bound). Tets of regions without a
 *            region point get distinct attributes chosen by TetGen (1, 2, ... when no
 *            region is given; larger than every given attribute otherwise).
 *            May be NULL if nregions = 0. */
typedef struct svam_plc {
    const double *V;
    size_t nv;
    const uint32_t *T;
    size_t nt;
    const int32_t *marker;
    const double *holes;
    size_t nholes;
    const double *regions;
    size_t nregions;
} svam_plc;

typedef struct svam_tet_options {
    size_t struct_size;       /* = sizeof(svam_tet_options); set by svam_tet_options_init */
    double max_volume;        /* bound on every tet's volume (TetGen -a); <= 0: none.
                                 TetGen's final mesh optimisation can leave a tet a little
                                 above it (measured: up to 0.04%) */
    double radius_edge_ratio; /* quality bound on circumradius / shortest edge (-q),
                                 e.g. 1.5; TetGen needs > 1.0 to terminate (values in
                                 (0, 1.0] are refused); 0 = no quality refinement */
    double min_dihedral;      /* with quality: also bound the smallest dihedral angle
                                 (degrees, 0 = TetGen's default); < 0 or >= 70 refused */
    int isolate;              /* 1 (default): run TetGen in a forked child. 0: run it in
                                 this process (benchmarks only: TetGen may crash or abort
                                 the process on input the validation does not catch) */
    size_t max_tets;          /* refuse (SVAM_E_LIMIT) meshes with more tets; 0 = the
                                 default SVAM_TET_DEFAULT_MAX_TETS. It also caps TetGen's
                                 Steiner points so that memory stays bounded. */
    int preserve_boundary;    /* 1: no Steiner points on input facets (-Y): the boundary
                                 triangles are exactly the input facets; default 0.
                                 It also keeps the volume refinement away from the
                                 boundary, and TetGen 1.5 fails assertions with it on
                                 some inputs (contained: SVAM_E_TETGEN) */
    double max_seconds;       /* isolated runs only: kill TetGen after this wall time
                                 (SVAM_E_LIMIT); <= 0: no limit. Default 0 */
    int validate;             /* 1 (default): exact validation of the PLC before meshing
                                 (O(nt log nt) plus the self-intersection test). 0 skips
                                 only the self-intersection test. */
    int debug_fault;          /* testing the isolation: 1 the child raises SIGSEGV, 2 it
                                 calls abort(), 3 it exits with status 3, before running
                                 TetGen; ignored when isolate = 0. Default 0. */
    size_t max_memory_mb;     /* isolated runs only: address-space limit of the child in
                                 MiB (setrlimit RLIMIT_AS; not in AddressSanitizer builds,
                                 where it would kill the sanitizer); running out is
                                 SVAM_E_LIMIT.
                                 0 (default): none. Either way the child volunteers to be
                                 the first victim of the Linux OOM killer. */
    int single_try;           /* 1: the caller's switches only, no retries with other
                                 switch sets after a TetGen failure (tests); default 0 */
    /* Optional: names PLC facet `facet` (an index into plc->T) for the message of a run
     * that failed on every switch set (e.g. "component 2 (relay.stl)"), writing at most
     * size bytes into buf. NULL (default): "PLC facet N (marker M)". */
    void (*describe_facet)(void *user, size_t facet, char *buf, size_t size);
    void *describe_user;
} svam_tet_options;

#define SVAM_TET_DEFAULT_MAX_TETS ((size_t)20000000)

/* Defaults: no volume bound, no quality, isolated, default limits, validation on. */
void svam_tet_options_init(svam_tet_options *o);

/* 1 if this build has TetGen, 0 if every call returns SVAM_E_UNSUPPORTED. */
int svam_tet_available(void);

/* Tetrahedralize the PLC (TetGen -pzA plus -q, -a, -Y, -S from opt; opt may be NULL
 * for the defaults). Constrained Delaunay when there is no quality bound; with one,
 * TetGen adds Steiner points to meet radius_edge_ratio, max_volume and the regions'
 * volume bounds.
 * TetGen 1.5.0 crashes, fails assertions (insphere_s: oriB != 0.0 during refinement)
 * or returns faces of no tet on some valid PLCs (thin slabs between a component and a
 * nearly flat wall, coplanar cocircular vertices of different facets). When a run fails
 * so (SVAM_E_TETGEN, or an output that fails the checks), the same PLC is meshed again
 * with other switch sets, each result checked the same way: the quality bound alone
 * (ratio at least 2.0), the volume bound alone, then the plain constrained Delaunay
 * tetrahedralization (no Steiner points away from the facets). The first valid mesh is
 * returned and a warning (ctx log level 1) names the switches that gave it; when all
 * fail, the message says where: near the centroid of a face TetGen left in no tet, on
 * the facet nearest to it, or, when TetGen gave no place (a crash, a failed assertion),
 * at the PLC's tightest place (the vertex nearest to a facet it is not on, relative to
 * its shortest edge), naming both facets (describe_facet); then the first failure's
 * message, with the count of the others and the last one's message. max_seconds bounds all the runs together (a retry gets what is left). single_try = 1
 * turns the retries off.
 * Errors: SVAM_E_INVALID_ARG (bad options, NULL arrays, non-finite values, index out of
 *         range, hole/region point on a facet or outside the surface),
 *         SVAM_E_BAD_MESH (fewer than 4 points, all coplanar, degenerate or duplicate
 *         facet, duplicate vertex, open or self-intersecting surface),
 *         SVAM_E_LIMIT (more than max_tets, counts beyond TetGen's int, max_seconds),
 *         SVAM_E_TETGEN (TetGen failed, crashed — "crashed (signal 11, SIGSEGV)" — or
 *         produced no tets), SVAM_E_NOMEM, SVAM_E_CANCELLED (ctx's progress callback,
 *         stage "tetgen", polled while the child runs), SVAM_E_UNSUPPORTED.
 * "Outside": a hole or region point is refused when it is outside the bounding box of
 * the PLC or when a ray from it along one of the six axis directions meets no facet
 * (exact test). A point in a concave pocket of the exterior can pass this test; TetGen
 * then ignores the hole.
 * Vertices closer than TetGen's tolerance (1e-8 of the bounding-box diagonal) are
 * merged by TetGen: one of them is left unreferenced in V and the faces use the other.
 * On failure *out is zeroed. */
svam_status svam_tet_mesh_plc(svam_ctx *ctx, const svam_plc *plc, const svam_tet_options *opt,
                              svam_tetmesh *out);

/* Delaunay tetrahedralization of the convex hull of pts (#n×3 doubles, finite, at least
 * 4 not coplanar; duplicates are allowed and left unreferenced), by TetGen (-z),
 * isolated in a child process. out->V is a copy of pts (no Steiner points), T the
 * Delaunay tets (positively oriented), F the hull faces (outward), region all 0.
 * For points in general position the result is unique, which makes it an oracle for
 * svam's own Delaunay. Errors as svam_tet_mesh_plc. */
svam_status svam_tet_delaunay(svam_ctx *ctx, const double *pts, size_t n, svam_tetmesh *out);

#ifdef __cplusplus
}
#endif
#endif
