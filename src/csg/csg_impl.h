/* csg/csg_impl.h — state shared by the files of the Boolean (csg.c, candidates.c, bsp.c,
 * classify.c, output.c, check.c). */
#ifndef SVAM_CSG_IMPL_H
#define SVAM_CSG_IMPL_H

#include "csg/internal.h"
#include "geom/internal.h"

/* Most steps across the combined bounding box (per axis): 2^17 − 4. The origin is the
 * box centre rounded to the grid (half a step off) and every point rounds to its nearest
 * grid point (another half step), so snapped coordinates stay within ±(2^16 − 1); then
 * support-plane normals are within 2^35 and offsets within 2^53 (exact in doubles), which
 * is what the filters in exact.c assume. */
#define CSG_GRID_SPAN SVAM_CSG_GRID_SPAN

/* Snapped input mesh. */
typedef struct csg_mesh {
    size_t nv, nt;
    int64_t *P;          /* #nv×3 grid coordinates */
    const uint32_t *T;   /* #nt×3, the caller's */
    int32_t *sup;        /* #nt support plane index (outward normal), -1 when degenerate */
    int32_t *bnd;        /* #nt×3 edge planes E20, E01, E12 as refs (2·plane + flip);
                            the triangle is where every oriented edge plane is <= 0;
                            -1 for a triangle without candidates (svam__csg_edge_plane) */
    uint8_t *cop;        /* #nt: a coplanar triangle (of either mesh) reaching into it was
                            inserted into its BSP: only such can cover its fragments */
    int32_t *box;        /* #nt×6 integer bbox */
} csg_mesh;

/* One edge of a fragment: it lies on plane ref (2·plane + flip, the polygon on the
 * oriented plane's <= 0 side) and ends at vertex vid. */
typedef struct csg_fe {
    int32_t ref;
    int32_t vid;
} csg_fe;

/* A convex fragment of an input triangle: edges fes[off..off+n), counter-clockwise seen
 * from the triangle's outside; off = CSG_WHOLE for a whole triangle, whose edges are its
 * own (svam__csg_fe). */
#define CSG_WHOLE UINT32_MAX
typedef struct csg_frag {
    uint32_t off, n;
    uint32_t tri;
    uint8_t mesh;
    int8_t keep; /* 0 drop, 1 keep as is, -1 keep reversed */
    uint8_t near_other; /* its triangle's box meets a triangle of the other input: it may
                           touch that one without being cut (edge on edge, a vertex in an
                           edge), so output.c looks for T-junctions on all its edges */
} csg_frag;

/* 2D grid over the (y, z) projections of a mesh's triangles, for rays along +x. */
typedef struct csg_grid {
    int g;
    double lo[2], cell[2];
    uint32_t *off; /* #g·g+1 */
    uint32_t *item;
} csg_grid;

typedef struct csg_state {
    svam_ctx *ctx;
    svam_csg_op op;
    int thorough;     /* search self-intersections among all nearby triangle pairs */
    int inputs_checked; /* both inputs passed check_input (closed, balanced edges) */
    int float_output; /* round the result to coordinates float32 holds exactly */
    double step, origin[3];
    svam__vec planes; /* svam__plane */
    svam__vec verts;  /* svam__vtx; first the input vertices of A then B */
    svam__vec frags;  /* csg_frag */
    svam__vec fes;    /* csg_fe */
    csg_mesh m[2];
    uint32_t vbase[2];
    uint32_t *vmap;   /* #nvA+nvB input vertex -> vertex record (merged by snapped position) */
    uint32_t norig;   /* records below this are snapped input vertices */
    uint32_t ffirst[3];  /* fragments of mesh k: [ffirst[k], ffirst[k+1]) */
    uint32_t *coff[2], *cand[2]; /* CSR: candidates of the other mesh per triangle */
    uint32_t *soff[2], *scand[2];/* CSR: triangles of the same mesh reaching into it */
    csg_grid grid[2];
    svam__topo topo[2];  /* exact-weld topology of the inputs */
    svam__vec hslot;     /* int32 per vertex: slot in hcache or -1 */
    svam__vec hcache;    /* svam__hom: exact coordinates computed so far */
    int oom;             /* the cache ran out of memory */
    int split_touching;  /* the output needed vertex copies where it touches itself */
} csg_state;

/* Closed boxes {xmin, ymin, zmin, xmax, ymax, zmax} a and q overlap (touching counts). */
static inline int svam__csg_box_overlap(const double *a, const double *q)
{
    return a[0] <= q[3] && q[0] <= a[3] && a[1] <= q[4] && q[1] <= a[4] && a[2] <= q[5] &&
           q[2] <= a[5];
}

/* csg.c: free what the result's check does not use (the vertex records, fragments,
 * candidate lists, ray grids, topologies, boxes and edge planes), so that the check's own
 * arrays reuse that memory; what stays: the inputs' snapped vertices, triangles, support
 * planes (m[].P, m[].sup, planes) and vmap. Idempotent; state_free frees the rest. */
void svam__csg_release_scratch(csg_state *S);

/* check.c: the exact check of the result (see there): SVAM_E_INTERNAL when triangles
 * cross, are degenerate or an edge is unbalanced (svam_csg_boolean then reruns with the
 * thorough search), SVAM_E_GEOMETRY when the result touches itself along an edge. */
svam_status svam__csg_check_result(csg_state *S, svam_csg_result *out, const uint32_t *outv,
                                   const uint32_t *posid);

/* check.c: svam_tri_tri_improper (same arguments and answer), cheap exact certificates
 * first: the result check's test of one pair. */
int svam__csg_pair_improper(const double *const a[3], const uint64_t ia[3], const double *const b[3],
                            const uint64_t ib[3]);

/* box_pairs.c: every pair t, u (either order) of the closed boxes box (#n×6) that overlap,
 * to fn once each, except pairs of a box of class 0 and one of class 1 (cls: #n values
 * 0, 1, 2). Stops at fn's first error. */
svam_status svam__csg_box_pairs(svam_ctx *ctx, const double *box, const uint8_t *cls, size_t n,
                                svam__bvh_pair_fn fn, void *user);

/* candidates.c: does triangle s (mesh ms) reach into the interior of triangle t (mesh
 * mt)? 0 when exactly not (see there). */
int svam__csg_reaches(const csg_state *S, int mt, uint32_t t, int ms, uint32_t s);
/* candidates.c: the CSR candidate lists coff/cand (other mesh) and soff/scand (same
 * mesh) of both inputs. */
svam_status svam__csg_find_candidates(csg_state *S);
/* bsp.c: every triangle with candidates split into fragments (S->frags, S->fes). */
svam_status svam__csg_split_all(csg_state *S);

/* Exact sign of plane q at vertex vid; exact coordinates are computed once and cached.
 * Returns -2 when out of memory (message written). */
int svam__csg_side(csg_state *S, uint32_t vid, const svam__plane *q);
/* Exact coordinates of vertex vid (cached); NULL when out of memory. */
const svam__hom *svam__csg_hom(csg_state *S, uint32_t vid);

/* svam__bvh_query with a fixed stack (no allocation per query; the trees are shallow:
 * median splits, so depth ~ log2 n). Same semantics: closed boxes, every hit once. */
svam_status svam__csg_bvh_query(svam_ctx *ctx, const svam__bvh *b, const double q[6],
                                svam__bvh_hit_fn fn, void *user);

/* Build out (mesh + provenance) from the kept fragments. */
svam_status svam__csg_output(csg_state *S, svam_csg_result *out);

/* classify.c: ray grids over each input, then keep/drop (and orientation) of every
 * fragment for the operation. */
svam_status svam__csg_build_ray_grid(csg_state *S, int mi);
svam_status svam__csg_classify_all(csg_state *S);
/* bsp.c: a x + b y + c z + d of plane p at grid point x, exact (the bounds of
 * CSG_GRID_SPAN keep every term within int64). */
int64_t svam__csg_plane_at(const svam__plane *p, const int64_t *x);
/* bsp.c: *out = plane ref >> 1 of pl, negated when ref is odd (a plane reference
 * carries its orientation in the low bit). */
void svam__csg_oriented(svam__plane *out, const svam__plane *pl, int32_t ref);
/* csg.c: edge plane j (bnd order) of triangle t of mesh mi, oriented with the triangle on
 * its <= 0 side: the stored one, or made on the spot for a triangle without candidates. */
void svam__csg_edge_plane(const csg_state *S, int mi, uint32_t t, int j, svam__plane *out);
/* csg.c: edge i of fragment f (for a whole triangle: plane ref -1 - i when its edge
 * planes are not stored, ending at the vertex record of corner i). */
csg_fe svam__csg_fe(const csg_state *S, const csg_frag *f, uint32_t i);
/* csg.c: the oriented plane of edge i of fragment f (a reference below 0 is -1 - j: edge
 * plane j of its triangle, not stored). */
void svam__csg_fe_plane(const csg_state *S, const csg_frag *f, uint32_t i, svam__plane *out);

#endif
