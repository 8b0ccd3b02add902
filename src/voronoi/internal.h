/* voronoi/internal.h — private helpers shared by the voronoi module's files. */
#ifndef SVAM_VORONOI_INTERNAL_H
#define SVAM_VORONOI_INTERNAL_H

#include "core/internal.h"
#include "geom/internal.h"
#include "svam/voronoi.h"
#include "svam/predicates.h"
#include <math.h>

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

/* SVAM_E_GEOMETRY naming both components (by names[i] too when names is not NULL), a
 * point where they meet, their triangles and how to proceed when two components share a
 * point (exact), else SVAM_OK. */
svam_status svam__cells_check_overlap(svam_ctx *ctx, const svam_mesh *comp,
                                      const svam__comp_tris *sc, const char *const *names);

/* The SVAM_E_GEOMETRY of two components a != b (0-based; names as above) that touch or
 * overlap near the point p: both named, p, detail (a parenthesis, or ""), and the two
 * ways to proceed (merge them into one component file, or move them apart). */
svam_status svam__cells_touch_fail(svam_ctx *ctx, const char *const *names, size_t a,
                                   size_t b, const double p[3], const char *detail);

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

/* ---- clean: clean.c (collapses), clean_guard.c (safety), clean_flip.c, clean_out.c --- */

/* Passes of each collapse kind (flips get three times as many). */
#define CLEAN_MAX_PASSES 4

typedef struct cl_state {
    svam_ctx *ctx;
    size_t nv, nt;
    const double *V;
    uint32_t *T;            /* #nt×3, updated in place */
    const int32_t *L;       /* #nt×2 labels */
    unsigned char *alive;   /* #nt */
    unsigned char *mask;    /* #nv box-plane mask */
    uint32_t *voff, *vlen, *vcap; /* vertex -> triangle lists in pool */
    svam__vec pool;         /* uint32 */
    uint32_t *stamp;        /* #nt scratch marks */
    uint32_t cur_stamp;
    double delta, cos_turn;
    double cand_len;        /* edges shorter than this are candidates in this pass */
    double cos_cur;         /* normal-turn bound of this pass */
    double cos_flat;        /* the bound of the decimation pass */
    int decimating;
    double *sdist;          /* #nv distance to the nearest component sample, or -1 */
    svam__bvh sbvh;         /* over the component samples (cells->sites, label >= 0) */
    const double *sites;
    uint32_t *site_idx;
    /* components */
    const svam_mesh *comp;
    svam__comp_tris ctris;  /* their triangles in one BVH */
    /* complex triangles, boxes only grow */
    svam__bvh tbvh;
    uint32_t *tpos, *tleaf, *parent;
    svam__vec heap;         /* heap_item */
    svam__vec sa, sb, chg;  /* uint32 scratch: star(a), star(b), changed triangles */
    svam__vec nbr;          /* uint32 scratch */
    double needle_len;      /* needle edges are collapsed up to this length */
    double cos_flip;        /* flips only where the surface turns less than this */
    size_t collapsed, removed_tris, flipped;
} cl_state;

/* One changed triangle nt, swept through the tetrahedron tet; test[0..ntest) are the
 * faces of tet not known to be clear of the components (nt among them). */
typedef struct safety_q {
    cl_state *s;
    uint32_t nt[3];
    uint32_t tet[4];
    uint32_t test[3][3];
    int ntest;
    int refused;
    double tet_box[6];      /* box of tet: a point outside it is outside tet */
    double test_box[3][6];  /* boxes of the test faces (test_box[0]: nt's) */
} safety_q;

/* The cleaned complex, before it replaces the arrays of the cells (clean_out.c). */
typedef struct cl_out {
    double *V;
    uint32_t *T;
    int32_t *label;
    uint32_t *cell_first, *cell_tris;
    unsigned char *cell_flip;
    double *cell_volume;
    size_t nv, nt;
} cl_out;

/* Small helpers of the clean files (cl_vx: the coordinates of vertex v). */
static inline double cl_dist(const double *p, const double *q)
{
    double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static inline int cl_popcount6(unsigned m)
{
    int k, n = 0;
    for (k = 0; k < 6; k++)
        n += (m >> k) & 1u;
    return n;
}

static inline const double *cl_vx(const cl_state *s, uint32_t v) { return s->V + 3 * (size_t)v; }

static inline int cl_tri_has(const uint32_t *t, uint32_t v)
{
    return t[0] == v || t[1] == v || t[2] == v;
}

/* triangle t with vertex a replaced by b */
static inline void cl_new_tri(const cl_state *s, uint32_t t, uint32_t a, uint32_t b,
                              uint32_t out[3])
{
    int k;
    for (k = 0; k < 3; k++)
        out[k] = s->T[3 * (size_t)t + k] == a ? b : s->T[3 * (size_t)t + k];
}

/* box of the n vertices ids */
static inline void cl_box_of(const cl_state *s, const uint32_t *ids, int n, double box[6])
{
    int k, d;
    for (d = 0; d < 3; d++)
        box[d] = box[d + 3] = cl_vx(s, ids[0])[d];
    for (k = 1; k < n; k++)
        for (d = 0; d < 3; d++) {
            double c = cl_vx(s, ids[k])[d];
            box[d] = c < box[d] ? c : box[d];
            box[d + 3] = c > box[d + 3] ? c : box[d + 3];
        }
}

/* The turn from triangle x to triangle y is below the angle of cosine cos_lim (their
 * normals make an angle whose cosine is at least cos_lim; false for a NaN). */
static inline int cl_turn_ok(const cl_state *s, const uint32_t *x, const uint32_t *y,
                             double cos_lim)
{
    double n0[3], n1[3], d, l0, l1;
    svam__tri_cross(cl_vx(s, x[0]), cl_vx(s, x[1]), cl_vx(s, x[2]), n0);
    svam__tri_cross(cl_vx(s, y[0]), cl_vx(s, y[1]), cl_vx(s, y[2]), n1);
    d = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
    l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
    l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
    return d >= cos_lim * l0 * l1;
}

/* clean.c: append t to the triangle list of v; out = alive triangles around v (the list
 * compacted on the way); grow the BVH boxes of t to its current geometry. */
svam_status svam__clean_vlist_push(cl_state *s, uint32_t v, uint32_t t);
svam_status svam__clean_star(cl_state *s, uint32_t v, svam__vec *out);
void svam__clean_bvh_grow(cl_state *s, uint32_t t);

/* clean_guard.c: run the component and complex queries of q (*ok = 0 when refused);
 * triangles x and y meet improperly; the collapse a -> b of the triangles in s->chg is
 * safe (*ok); distance of v to the nearest component sample (cached); triangle nt, or
 * every triangle the collapse a -> b changes, keeps its clearance from the samples. */
svam_status svam__clean_run_query(cl_state *s, safety_q *q, int *ok);
int svam__clean_improper(const cl_state *s, const uint32_t *x, const uint32_t *y);
svam_status svam__clean_safety(cl_state *s, uint32_t a, uint32_t b, int *ok);
double svam__clean_sample_dist(cl_state *s, uint32_t v);
int svam__clean_tri_clear(cl_state *s, const uint32_t *nt);
int svam__clean_clearance_ok(cl_state *s, uint32_t a, uint32_t b);

/* clean_flip.c: the cosine of the smallest angle of triangle p q r; flip passes until
 * none flips (at most 3 * CLEAN_MAX_PASSES). */
double svam__clean_max_cos(const double *p, const double *q, const double *r);
svam_status svam__clean_flip_passes(cl_state *s);

/* clean_out.c: smallest edge length and number of distinct edges shorter than delta;
 * the alive part of s renumbered into o with its cell lists; free o. */
svam_status svam__clean_edge_stats(svam_ctx *ctx, const double *V, const uint32_t *T, size_t nt,
                                   double delta, double *min_len, size_t *nshort);
svam_status svam__clean_compact(cl_state *s, size_t ncomp, cl_out *o);
void svam__clean_out_free(svam_ctx *ctx, cl_out *o);

#endif
