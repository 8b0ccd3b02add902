/* layers/internal.h — private cross-file helpers of the layers module (interval volumes).
 * Based on: marching tetrahedra / interval volumes (Nielson & Sung 1997), exact per-tet
 * band volumes (docs/design.md §5). */
#ifndef SVAM_LAYERS_INTERNAL_H
#define SVAM_LAYERS_INTERNAL_H

#include "svam/layers.h"
#include "core/internal.h"

/* One output triangle before renumbering: v are global point ids. */
typedef struct svam__ltri {
    uint32_t v[3];
    uint32_t tet;
    int32_t level;
} svam__ltri;

/* Edge point on edge (a < b) at level k, in the chain of vertex a. */
typedef struct svam__lnode {
    uint32_t b;
    uint32_t k;
    uint32_t id;
    uint32_t next;   /* next node of vertex a's chain, UINT32_MAX = end */
} svam__lnode;

/* Points shared by both materials: mesh vertices (through vmap) and edge points, keyed by
 * what defines them (edge and level), never by coordinates: each edge point hangs in a
 * chain owned by its edge's smaller vertex (a few nodes per vertex, created close in time
 * for close vertices, so lookups stay in cache). */
typedef struct svam__lpoints {
    svam__vec xyz;        /* 3 doubles per point */
    svam__vec is_vertex;  /* 1 byte per point: 1 when the point is a mesh vertex */
    uint32_t *vmap;       /* #nv×2: [2v] = 1 + point id of mesh vertex v (0 = none yet),
                             [2v+1] = first node of v's chain (UINT32_MAX = none) */
    svam__vec nodes;      /* svam__lnode */
} svam__lpoints;

/* State of one extraction pass over the tets. */
typedef struct svam__lx {
    svam_ctx *ctx;
    const svam_tetmesh *m;
    const double *u;
    const double *lev;    /* #nlev levels in u units, ascending */
    size_t nlev;
    const uint32_t *cls;  /* #nv: number of levels <= u[v] (the band of v) */
    svam__lpoints pts;
    svam__vec tris[2];    /* svam__ltri per output (material index = band & 1) */
    int collapsed;        /* a point fell on a mesh vertex: ties need cleaning */
} svam__lx;

/* levels.c */
svam_status svam__layers_levels(svam_ctx *ctx, const svam_layers_options *opt,
                                double **levels, size_t *nlevels);
svam_status svam__layers_check_input(svam_ctx *ctx, const svam_tetmesh *m, const double *u);
/* A copy of u (*u_out, #nv doubles, owned by the caller) in which vertex values are
 * moved inside their band (band: #nv classes from svam__layers_classify) until every
 * level crossing on a tet edge lies at least clearance (a quarter of the edge on edges
 * shorter than 4·clearance) from both ends; *moved counts the changed values. Classes
 * never change. */
svam_status svam__layers_clear_levels(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                      const double *lev, size_t nlev, const uint32_t *band,
                                      double clearance, double **u_out, size_t *moved);
svam_status svam__layers_classify(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                  const double *lev, size_t nlev, uint32_t **cls);

/* thickness.c: |∇u| in tet t (0 for a flat tet). */
double svam__layers_gradient_norm(const svam_tetmesh *m, const double *u, size_t t);

/* extract.c */
svam_status svam__lx_init(svam__lx *x, svam_ctx *ctx, const svam_tetmesh *m, const double *u);
void svam__lx_free(svam__lx *x);
/* Point id of mesh vertex v. */
svam_status svam__lx_vertex(svam__lx *x, uint32_t v, uint32_t *id);
/* Point id where level k crosses the edge from vertex lo (below) to hi (above). */
svam_status svam__lx_edge(svam__lx *x, uint32_t lo, uint32_t hi, uint32_t k, uint32_t *id);
/* Level-k polygon of tet t (normal towards increasing u) into p (<= 4 ids); *n its size. */
svam_status svam__lx_level_polygon(svam__lx *x, uint32_t t, const uint32_t c[4], uint32_t k,
                                   uint32_t *p, int *n);
/* Fan-triangulate polygon p (consecutive repeats removed first) into tris[out]. */
svam_status svam__lx_emit(svam__lx *x, int out, const uint32_t *p, int n, int reverse,
                          uint32_t tet, int32_t level);

/* Emit the parts of local face `face` of tet t (outward) into the band of each part. */
svam_status svam__lx_clip_face(svam__lx *x, uint32_t t, int face, const uint32_t c[4]);

/* The mesh vertices of local face `face` of tet t, in outward order. */
void svam__lx_face_vertices(const svam__lx *x, uint32_t t, int face, uint32_t v[3]);

/* manifold.c */
/* Remove coincident opposite pairs (by vertex ids) from tris. Only triangles whose three
 * points are mesh vertices can coincide (a level lying in a tet face), so only those are
 * compared. */
svam_status svam__layers_cancel_pairs(svam_ctx *ctx, const svam__lpoints *pts, svam__vec *tris);
/* *yes = 1 when the triangles (ids < npoints) form a 2-manifold by index: every edge used
 * once each way, one fan per vertex. Used on the domain boundary: when it is manifold and
 * no point fell on a mesh vertex, the material surfaces are manifold by construction. */
svam_status svam__layers_is_manifold(svam_ctx *ctx, const svam__vec *tris, size_t npoints,
                                     int *yes);
/* Turn tris into a mesh: with manifold != 0, pair triangles around every edge and give
 * each vertex fan its own vertex copy; otherwise just renumber used points. Writes the
 * mesh and (if not NULL) provenance arrays. */
svam_status svam__layers_assemble(svam_ctx *ctx, const svam__lpoints *pts, const svam__vec *tris,
                                  int manifold, svam_mesh *mesh, uint32_t **tri_tet,
                                  int32_t **tri_level);

#endif
