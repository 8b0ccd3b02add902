/* geom/internal.h — helpers shared inside src/geom and by other modules that need them:
 * stable radix sort, exact welding and edge topology of a triangle mesh, and a BVH over
 * axis-aligned boxes (box overlap queries and all overlapping pairs). Symbols svam__*. */
#ifndef SVAM_GEOM_INTERNAL_H
#define SVAM_GEOM_INTERNAL_H

#include "core/internal.h"
#include "svam/mesh.h"

/* ---- Sorting ------------------------------------------------------------------------ */

/* Sort the pairs (keys[i], vals[i]) by key, stably (equal keys keep their order). The
 * passes follow the digits the keys use (found in one read of them). O(n) extra memory. */
svam_status svam__radix_sort_u64(svam_ctx *ctx, uint64_t *keys, uint32_t *vals, size_t n);

/* order[0..n) = 0..n-1 sorted by (bucket[i], key[i], i); buckets < nbuckets. A counting
 * sort on the bucket, then each bucket by key (for many small buckets: edges by their
 * smaller vertex). */
svam_status svam__bucket_sort(svam_ctx *ctx, const uint32_t *bucket, const uint64_t *key,
                              size_t n, size_t nbuckets, uint32_t *order);

/* Order-preserving map of a finite double to uint64 (-0.0 maps like +0.0). */
uint64_t svam__double_key(double x);

/* Box {xmin, ymin, zmin, xmax, ymax, zmax} of triangle t of m; grow box by add. */
void svam__tri_box(const svam_mesh *m, size_t t, double box[6]);
void svam__box_grow(double box[6], const double add[6]);

/* Neumaier compensated summation: s[0] sum, s[1] compensation; the total is s[0] + s[1]. */
void svam__sum_add(double *s, double x);
/* det[a-o, b-o, c-o] in doubles (6 × the signed volume of the tet o, a, b, c). */
double svam__det_rel(const double *a, const double *b, const double *c, const double *o);

/* Exact accumulator of sums of determinants (a Kulisch-style long fixed-point sum in
 * 32-bit limbs covering the whole double range): order-independent and exact; rounded
 * once at the end. Only for coordinates where svam__exact_range holds (so that Dekker's
 * products neither overflow nor underflow). */
#define SVAM__XSUM_LIMBS 72
typedef struct svam__xsum {
    int64_t limb[SVAM__XSUM_LIMBS];
    uint32_t adds;
} svam__xsum;
void svam__xsum_init(svam__xsum *x);
/* add det[a, b, c] = a · (b × c) exactly */
void svam__xsum_add_det(svam__xsum *x, const double *a, const double *b, const double *c);
void svam__xsum_merge(svam__xsum *dst, const svam__xsum *src);
/* the sum, correctly rounded to a double (0.0 exactly when the sum is 0) */
double svam__xsum_round(const svam__xsum *x);
/* 1 if every coordinate of m is 0 or has magnitude in [2^-300, 2^300] */
int svam__exact_range(const svam_mesh *m);

/* ---- Exact weld and edge topology ---------------------------------------------------- */

/* Check T's indices < nv, nv fits uint32, coordinates finite. what names the mesh in
 * messages. */
svam_status svam__mesh_validate(svam_ctx *ctx, const svam_mesh *m);

/* A point strictly inside the closed outward mesh m (its winding number 1), in out[3]:
 * 1, or 0 when none was found (degenerate or open meshes). For holes and region points
 * of a PLC. */
int svam__mesh_interior_point(const svam_mesh *m, double out[3]);

/* Exact weld: vid[i] (#nv) is the welded id of input vertex i; ids are numbered in order
 * of first occurrence; rep[id] (#nu) is the smallest input index of id. Both allocated. */
svam_status svam__weld_exact(svam_ctx *ctx, const double *V, size_t nv, uint32_t **vid,
                             uint32_t **rep, size_t *nu);

typedef struct svam__topo {
    size_t nt, nu;
    uint32_t *vid;        /* #nv input vertex -> welded id */
    uint32_t *rep;        /* #nu welded id -> smallest input index */
    uint32_t *tw;         /* #nt×3 triangles in welded ids */
    unsigned char *cdeg;  /* #nt: 1 if the triangle repeats a welded vertex (ignored by
                             the edge structure) */
    uint32_t *he;         /* #nhe half-edges 3t+k (edge tw[3t+k] -> tw[3t+(k+1)%3]) of the
                             non-cdeg triangles, sorted by (min, max) vertex then by 3t+k */
    size_t nhe;
    uint32_t *edge;       /* #ne+1 offsets into he: edge e's uses are he[edge[e]..edge[e+1]) */
    size_t ne;
    uint32_t *shell;      /* #nt shell id (numbered by lowest triangle), SVAM_NONE if cdeg */
    size_t nshells;
} svam__topo;

/* Build the topology of m (validated first). */
svam_status svam__topo_build(svam_ctx *ctx, const svam_mesh *m, svam__topo *out);
void svam__topo_free(svam_ctx *ctx, svam__topo *t);

/* svam_mesh_diagnose that also appends every self-intersecting triangle pair (a < b, two
 * uint32 per element of pairs, which must hold 2×uint32 elements) as it counts them. */
svam_status svam__mesh_diagnose_listing(svam_ctx *ctx, const svam_mesh *m, svam_mesh_report *out,
                                        svam__vec *pairs);

/* Endpoints (welded) of half-edge h = 3t+k of topo. */
#define SVAM__HE_FROM(tp, h) ((tp)->tw[(h)])
#define SVAM__HE_TO(tp, h) ((tp)->tw[3 * ((h) / 3) + ((h) % 3 + 1) % 3])

/* Union-find with path halving over n elements. */
typedef struct svam__uf {
    uint32_t *parent;
    size_t n;
} svam__uf;
svam_status svam__uf_init(svam_ctx *ctx, svam__uf *uf, size_t n);
uint32_t svam__uf_find(svam__uf *uf, uint32_t x);
/* Join: the smaller root becomes the root (keeps numbering deterministic). */
void svam__uf_union(svam__uf *uf, uint32_t a, uint32_t b);
void svam__uf_free(svam_ctx *ctx, svam__uf *uf);

/* Exact: are the three points collinear (or coincident)? (all three coordinate-plane
 * projections have orient2d == 0) */
int svam__collinear3(const double *a, const double *b, const double *c);

/* Nesting parity of closed shells: for each shell s (of topo/m), par[s] = number of OTHER
 * closed shells (closed[s] != 0) containing a vertex of s, mod 2, by exact ray parity
 * (symbolically perturbed ray along +x). Shells with closed[s] == 0 get parity 0 and are
 * not used as containers. par is #nshells. */
svam_status svam__shell_parity(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                               const unsigned char *closed, unsigned char *par);

/* Triangles grouped by shell: shell s has tri[start[s]..start[s+1]) in triangle order.
 * start is #nshells+1, tri #nt (cdeg triangles are in no shell); both allocated. */
svam_status svam__group_by_shell(svam_ctx *ctx, const svam__topo *tp, uint32_t **start,
                                 uint32_t **tri);

/* Signed volume of every shell (vol, #nshells) and of the whole mesh (total, may be
 * NULL): exact sums rounded once when svam__exact_range(m), else compensated. */
svam_status svam__shell_volumes(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                                double *vol, double *total);

/* Orientation of closed shells. open[s] (#nshells) marks shells with a boundary edge;
 * vol from svam__shell_volumes. sign_ok[s] = 1 when shell s's signed volume has the sign
 * its nesting parity asks for (> 0 when inside an even number of other closed shells,
 * < 0 when odd), -1 when it has the opposite sign (flipping the shell fixes it), 0 when
 * the volume is zero. Open shells get whatever their volume says and should be judged by
 * the caller. first_bad: lowest triangle of a shell with sign_ok != 1, or SVAM_NONE. */
svam_status svam__shell_signs(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                              const unsigned char *open, const double *vol, int *sign_ok,
                              uint32_t *first_bad);

/* dup_of[t] (#nt) = the earliest triangle with the same welded vertex set as t, or
 * SVAM_NONE when t is the first of its set (or combinatorially degenerate). */
svam_status svam__find_duplicates(svam_ctx *ctx, const svam__topo *tp, uint32_t *dup_of);

/* ---- BVH over axis-aligned boxes ---------------------------------------------------- */

/* Boxes are {xmin, ymin, zmin, xmax, ymax, zmax}; overlap is of CLOSED boxes (touching
 * counts; exact comparisons of the given doubles). Build: boxes ordered along the Morton
 * curve of their centres (ties by index), ranges halved; leaves hold at most 4 boxes.
 * Deterministic. */
typedef struct svam__bvh {
    size_t n;          /* boxes */
    size_t nnodes;
    double *nbox;      /* #nnodes×6 node boxes */
    uint32_t *left;    /* #nnodes: first child (second child is left+1), or SVAM_NONE for a leaf */
    uint32_t *first;   /* #nnodes: leaf range start in perm */
    uint32_t *count;   /* #nnodes: leaf box count (0 for inner nodes) */
    uint32_t *perm;    /* #n box indices in leaf order */
    double *box;       /* #n×6 copy of the input boxes in leaf order: box of perm[i] at 6i */
} svam__bvh;

svam_status svam__bvh_build(svam_ctx *ctx, const double *boxes, size_t n, svam__bvh *out);
void svam__bvh_free(svam_ctx *ctx, svam__bvh *b);

/* Callbacks return SVAM_OK to go on; any other status stops the query and is returned. */
typedef svam_status (*svam__bvh_hit_fn)(void *user, uint32_t i);
typedef svam_status (*svam__bvh_pair_fn)(void *user, uint32_t i, uint32_t j);

/* Every box i overlapping q, in no particular (but deterministic) order. Allocates
 * nothing (a fixed stack: the tree is balanced), so it fails only when fn does. */
svam_status svam__bvh_query(svam_ctx *ctx, const svam__bvh *b, const double q[6],
                            svam__bvh_hit_fn fn, void *user);
/* Every unordered pair i < j of overlapping boxes of b, once each. */
svam_status svam__bvh_self_pairs(svam_ctx *ctx, const svam__bvh *b, svam__bvh_pair_fn fn,
                                 void *user);
/* Every pair (i of a, j of b) of overlapping boxes. */
svam_status svam__bvh_pairs(svam_ctx *ctx, const svam__bvh *a, const svam__bvh *b,
                            svam__bvh_pair_fn fn, void *user);


/* ---- Repair steps (repair.c drives; repair_weld.c, repair_degenerate.c, repair_holes.c) */

/* The mesh being repaired: V #nv×3 doubles, T #nt×3 uint32, both owned, with room for
 * vcap vertices and tcap triangles. */
typedef struct svam__rmesh {
    double *V;
    uint32_t *T;
    size_t nv, nt, vcap, tcap;
} svam__rmesh;

/* Room for at least nv vertices and nt triangles in total (grows geometrically). */
svam_status svam__rmesh_reserve(svam_ctx *ctx, svam__rmesh *w, size_t nv, size_t nt);
/* The mesh view of w (no copy). */
svam_mesh svam__rmesh_view(const svam__rmesh *w);
/* Renumber the vertices by target (#nv): target[i] == i keeps vertex i (in order),
 * target[i] < i merges it into that earlier kept vertex, SVAM_NONE drops it (no triangle
 * may use it). nkeep = number of kept vertices. */
svam_status svam__rmesh_renumber(svam_ctx *ctx, svam__rmesh *w, const uint32_t *target,
                                 size_t nkeep);
/* Remove the triangles with drop[t] != 0 (#nt), keeping the order of the rest. */
void svam__rmesh_drop(svam__rmesh *w, const unsigned char *drop);

/* The tolerance the near weld and the T-junction split use: opt->weld_tolerance, or when
 * it is 0 weld_fraction × the median length of the non-zero edges (0 for a mesh without
 * one). */
svam_status svam__repair_tolerance(svam_ctx *ctx, const svam__rmesh *w,
                                   const svam_repair_options *opt, double *tol);
/* SVAM_REPAIR_WELD_NEAR at tol (> 0): counts into rep->vertices_welded_near;
 * SVAM_E_BAD_MESH when the weld would collapse too much (see mesh.h). */
svam_status svam__repair_weld_near(svam_ctx *ctx, svam__rmesh *w, double tol,
                                   svam_repair_report *rep);
/* SVAM_REPAIR_TJUNCTIONS at tol: rep->tjunctions_split. */
svam_status svam__repair_tjunctions(svam_ctx *ctx, svam__rmesh *w, double tol,
                                    svam_repair_report *rep);
/* Zero-area triangles with distinct vertices (flat to 1e-8 of their size or to the
 * absolute flat_tol >= 0) and folded pairs removed by flips and collapses:
 * rep->degenerate_flipped / _collapsed / _left. */
svam_status svam__repair_zero_area(svam_ctx *ctx, svam__rmesh *w, double flat_tol,
                                   svam_repair_report *rep);
/* SVAM_REPAIR_HOLES: loops of at most max_edges edges filled; rep->holes_* and hole[].
 * union_follows: a fill may cross the rest of the mesh (not itself). */
svam_status svam__repair_holes(svam_ctx *ctx, svam__rmesh *w, size_t max_edges,
                               int union_follows, svam_repair_report *rep);

/* q = the point of triangle (a, b, c) closest to p, in doubles (any p; a degenerate
 * triangle gives a point of it). For distances and messages, not for decisions. (tritri.c) */
void svam__closest_on_triangle(const double *p, const double *a, const double *b,
                               const double *c, double *q);

#endif
