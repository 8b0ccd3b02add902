/* tet/tet_check.c — exact validation of point sets and piecewise linear complexes before
 * TetGen sees them (TetGen crashes or aborts instead of reporting most defects), and of
 * the neighbour table it returns.
 * Based on: Shewchuk's exact orientation predicates (svam/predicates.h) and the exact
 * mesh diagnosis of svam/mesh.h (weld, edge uses, self-intersections); the PLC
 * conditions are those of Si, "TetGen" (ACM TOMS 2015), section 2. */
#include "internal.h"
#include "core/internal.h"
#include "svam/mesh.h"
#include "svam/predicates.h"
#include "geom/internal.h"

#include <math.h>
#include <stdio.h>

static int orient3(const double *a, const double *b, const double *c, const double *d)
{
    return svam_orient3d_sign(a, b, c, d);
}

/* orient2d of the projection of a, b, c onto coordinates (u, v) */
static int orient2uv(const double *a, const double *b, const double *c, int u, int v)
{
    double pa[2], pb[2], pc[2];
    pa[0] = a[u], pa[1] = a[v], pb[0] = b[u], pb[1] = b[v], pc[0] = c[u], pc[1] = c[v];
    return svam_orient2d_sign(pa, pb, pc);
}

static int collinear(const double *a, const double *b, const double *c)
{
    return orient2uv(a, b, c, 0, 1) == 0 && orient2uv(a, b, c, 1, 2) == 0 &&
           orient2uv(a, b, c, 2, 0) == 0;
}

static int all_finite(const double *x, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (!isfinite(x[i]))
            return 0;
    return 1;
}

static size_t first_nonfinite(const double *x, size_t n)
{
    size_t i;
    for (i = 0; i < n && isfinite(x[i]); i++)
        ;
    return i;
}

/* Four points that span space: TetGen asserts instead of failing without them. */
static svam_status check_spanning(svam_ctx *ctx, const double *V, size_t nv, const char *what)
{
    size_t i, b = 0, c = 0;
    if (nv < 4)
        return svam__fail(ctx, SVAM_E_BAD_MESH, "%s: %lu points, a tetrahedral mesh needs at least 4",
                          what, (unsigned long)nv);
    for (i = 1; i < nv && !b; i++)
        if (V[3 * i] != V[0] || V[3 * i + 1] != V[1] || V[3 * i + 2] != V[2])
            b = i;
    for (i = b + 1; b && i < nv && !c; i++)
        if (!collinear(V, V + 3 * b, V + 3 * i))
            c = i;
    for (i = 1; c && i < nv; i++)
        if (orient3(V, V + 3 * b, V + 3 * c, V + 3 * i) != 0)
            return SVAM_OK;
    if (!b)
        return svam__fail(ctx, SVAM_E_BAD_MESH, "%s: all %lu points coincide", what, (unsigned long)nv);
    return svam__fail(ctx, SVAM_E_BAD_MESH, "%s: all %lu points are %s (exactly), nothing to fill",
                      what, (unsigned long)nv, c ? "coplanar" : "collinear");
}

svam_status svam__tet_check_points(svam_ctx *ctx, const double *V, size_t nv, const char *what)
{
    if (!all_finite(V, 3 * nv)) {
        size_t k = first_nonfinite(V, 3 * nv);
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: vertex %lu has a non-finite coordinate",
                          what, (unsigned long)(k / 3));
    }
    return check_spanning(ctx, V, nv, what);
}

/* ---- facets ------------------------------------------------------------------------ */

static svam_status check_indices(svam_ctx *ctx, const svam_plc *plc)
{
    size_t t;
    int k;
    for (t = 0; t < plc->nt; t++)
        for (k = 0; k < 3; k++)
            if (plc->T[3 * t + k] >= plc->nv)
                return svam__fail(ctx, SVAM_E_INVALID_ARG,
                                  "PLC: facet %lu uses vertex %lu, but there are only %lu vertices",
                                  (unsigned long)t, (unsigned long)plc->T[3 * t + k], (unsigned long)plc->nv);
    return SVAM_OK;
}

/* Closed, no degenerate/duplicate facet, no duplicate vertex, no improper intersection:
 * read off the exact diagnosis. Edges used 3+ times are fine: internal facets. */
static svam_status check_surface(svam_ctx *ctx, const svam_plc *plc, int self_intersections)
{
    svam_mesh m;
    svam_mesh_report r;
    svam_diagnose_options dopt;
    svam_status st;
    m.V = (double *)plc->V, m.T = (uint32_t *)plc->T, m.nv = plc->nv, m.nt = plc->nt;
    svam_diagnose_options_init(&dopt);
    dopt.skip_self_intersections = !self_intersections;
    st = svam_mesh_diagnose(ctx, &m, &dopt, &r);
    if (st != SVAM_OK)
        return svam__prefix(ctx, st, "PLC");
    if (r.vertices < plc->nv)
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "PLC: %lu vertices but only %lu distinct positions: duplicate vertices "
                          "(TetGen merges them and loses the facets)",
                          (unsigned long)plc->nv, (unsigned long)r.vertices);
    if (r.degenerate_triangles)
        return svam__fail(ctx, SVAM_E_BAD_MESH, "PLC: %lu degenerate facets (first: facet %lu)",
                          (unsigned long)r.degenerate_triangles, (unsigned long)r.first_degenerate_triangle);
    if (r.duplicate_triangles)
        return svam__fail(ctx, SVAM_E_BAD_MESH, "PLC: %lu duplicate facets (first: facets %lu and %lu)",
                          (unsigned long)r.duplicate_triangles, (unsigned long)r.first_duplicate_triangle[0],
                          (unsigned long)r.first_duplicate_triangle[1]);
    if (r.boundary_edges)
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "PLC: %lu edges are used by only one facet, the surface is open "
                          "(first: vertices %lu-%lu)",
                          (unsigned long)r.boundary_edges, (unsigned long)r.first_boundary_edge[0],
                          (unsigned long)r.first_boundary_edge[1]);
    if (r.self_intersections_tested && r.self_intersections)
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "PLC: %lu pairs of facets intersect (first: facets %lu and %lu)",
                          (unsigned long)r.self_intersections, (unsigned long)r.first_intersecting_pair[0],
                          (unsigned long)r.first_intersecting_pair[1]);
    return SVAM_OK;
}

/* ---- hole and region points ----------------------------------------------------------- */

/* Is p in the closed triangle abc (exactly; abc not collinear)? */
static int on_triangle(const double *a, const double *b, const double *c, const double *p)
{
    int u = 0, s = 0;
    if (orient3(a, b, c, p) != 0)
        return 0;
    /* a coordinate projection in which the triangle keeps its area */
    for (u = 0; u < 3 && s == 0; u++)
        s = orient2uv(a, b, c, u, (u + 1) % 3);
    u--;
    {
        int v = (u + 1) % 3;
        return orient2uv(a, b, p, u, v) * s >= 0 && orient2uv(b, c, p, u, v) * s >= 0 &&
               orient2uv(c, a, p, u, v) * s >= 0;
    }
}

/* Does the ray from p along axis ax (dir = ±1) meet the closed triangle abc? Rays that
 * graze an edge count as meeting it (only "meets nothing" is acted on). */
static int ray_meets(const double *a, const double *b, const double *c, const double *p, int ax, int dir)
{
    int u = (ax + 1) % 3, v = (ax + 2) % 3;
    int n = orient2uv(a, b, c, u, v), d;
    if (n == 0)
        return 0; /* the triangle is parallel to the ray: its neighbours are met instead */
    if (orient2uv(a, b, p, u, v) * n < 0 || orient2uv(b, c, p, u, v) * n < 0 ||
        orient2uv(c, a, p, u, v) * n < 0)
        return 0;
    /* along p + t e_ax the plane is crossed at t = -det[b-a, c-a, p-a] / n_ax */
    d = orient3(a, b, c, p);
    return d == 0 || d * n * dir < 0;
}

/* A point tested against the facets the BVH finds near it. */
typedef struct probe {
    const svam_plc *plc;
    const double *p;
    int ax, dir;      /* the ray along axis ax in direction dir; ax < 0: "on a facet?" */
    int hit;
    uint32_t facet;
} probe;

static svam_status probe_facet(void *user, uint32_t t)
{
    probe *pr = (probe *)user;
    const double *V = pr->plc->V;
    const uint32_t *f = pr->plc->T + 3 * (size_t)t;
    const double *a = V + 3 * (size_t)f[0], *b = V + 3 * (size_t)f[1], *c = V + 3 * (size_t)f[2];
    if (pr->hit)
        return SVAM_OK;
    pr->hit = pr->ax < 0 ? on_triangle(a, b, c, pr->p) : ray_meets(a, b, c, pr->p, pr->ax, pr->dir);
    pr->facet = t;
    return SVAM_OK;
}

typedef struct facet_index {
    svam__bvh bvh;
    double bbox[6]; /* of the facets' vertices */
} facet_index;

static void point_box(const double *p, double q[6])
{
    int k;
    for (k = 0; k < 3; k++)
        q[k] = q[3 + k] = p[k];
}

/* Which facet p lies on (SVAM_NONE: none). */
static svam_status facet_under(svam_ctx *ctx, const svam_plc *plc, const facet_index *fi, const double *p,
                               uint32_t *facet)
{
    probe pr;
    double q[6];
    svam_status st;
    point_box(p, q);
    pr.plc = plc, pr.p = p, pr.ax = -1, pr.dir = 0, pr.hit = 0, pr.facet = SVAM_NONE;
    st = svam__bvh_query(ctx, &fi->bvh, q, probe_facet, &pr);
    *facet = pr.hit ? pr.facet : SVAM_NONE;
    return st;
}

/* The first of the six axis rays from p that meets no facet (6: all meet one). Each
 * ray is a degenerate box from p to the facets' bounding box. */
static svam_status ray_to_nowhere(svam_ctx *ctx, const svam_plc *plc, const facet_index *fi, const double *p,
                                  int *ray)
{
    svam_status st = SVAM_OK;
    int r;
    for (r = 0; r < 6 && st == SVAM_OK; r++) {
        probe pr;
        double q[6];
        point_box(p, q);
        pr.plc = plc, pr.p = p, pr.ax = r / 2, pr.dir = r % 2 ? 1 : -1, pr.hit = 0, pr.facet = SVAM_NONE;
        if (pr.dir > 0)
            q[3 + pr.ax] = fi->bbox[3 + pr.ax];
        else
            q[pr.ax] = fi->bbox[pr.ax];
        st = svam__bvh_query(ctx, &fi->bvh, q, probe_facet, &pr);
        if (st == SVAM_OK && !pr.hit)
            break;
    }
    *ray = r;
    return st;
}

static svam_status check_point_inside(svam_ctx *ctx, const svam_plc *plc, const facet_index *fi,
                                      const double *p, const char *kind, size_t idx)
{
    uint32_t facet;
    int k, ray;
    svam_status st;
    for (k = 0; k < 3; k++)
        if (!(p[k] > fi->bbox[k] && p[k] < fi->bbox[3 + k]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "PLC: %s point %lu (%g, %g, %g) is outside the surface's bounding box",
                              kind, (unsigned long)idx, p[0], p[1], p[2]);
    st = facet_under(ctx, plc, fi, p, &facet);
    if (st == SVAM_OK && facet != SVAM_NONE)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "PLC: %s point %lu (%g, %g, %g) lies on facet %lu",
                          kind, (unsigned long)idx, p[0], p[1], p[2], (unsigned long)facet);
    if (st == SVAM_OK)
        st = ray_to_nowhere(ctx, plc, fi, p, &ray);
    if (st == SVAM_OK && ray < 6)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "PLC: %s point %lu (%g, %g, %g) is outside the surface (the ray along %c%c "
                          "meets no facet)",
                          kind, (unsigned long)idx, p[0], p[1], p[2], ray % 2 ? '+' : '-', "xyz"[ray / 2]);
    return st;
}

/* TetGen crashes on a vertex in no facet that lies on one. */
static svam_status check_free_vertices(svam_ctx *ctx, const svam_plc *plc, const facet_index *fi)
{
    unsigned char *used = (unsigned char *)svam__calloc(ctx, plc->nv, 1);
    svam_status st = SVAM_OK;
    size_t i, bad = 0;
    uint32_t facet = SVAM_NONE;
    if (!used)
        return svam__nomem(ctx, "PLC vertex flags");
    for (i = 0; i < 3 * plc->nt; i++)
        used[plc->T[i]] = 1;
    for (i = 0; i < plc->nv && st == SVAM_OK && facet == SVAM_NONE; i++)
        if (!used[i])
            st = facet_under(ctx, plc, fi, plc->V + 3 * i, &facet), bad = i;
    svam__free(ctx, used);
    if (st == SVAM_OK && facet != SVAM_NONE)
        return svam__fail(ctx, SVAM_E_BAD_MESH, "PLC: vertex %lu is in no facet but lies on facet %lu",
                          (unsigned long)bad, (unsigned long)facet);
    return st;
}

static svam_status build_facet_index(svam_ctx *ctx, const svam_plc *plc, facet_index *fi)
{
    double *box = (double *)svam__malloc_array(ctx, plc->nt, 6 * sizeof(double));
    size_t t;
    int j, k;
    svam_status st;
    if (!box)
        return svam__nomem(ctx, "PLC facet boxes");
    for (k = 0; k < 3; k++)
        fi->bbox[k] = HUGE_VAL, fi->bbox[3 + k] = -HUGE_VAL;
    for (t = 0; t < plc->nt; t++)
        for (k = 0; k < 3; k++) {
            double lo = HUGE_VAL, hi = -HUGE_VAL;
            for (j = 0; j < 3; j++) {
                double x = plc->V[3 * (size_t)plc->T[3 * t + j] + k];
                lo = x < lo ? x : lo;
                hi = x > hi ? x : hi;
            }
            box[6 * t + k] = lo, box[6 * t + 3 + k] = hi;
            fi->bbox[k] = lo < fi->bbox[k] ? lo : fi->bbox[k];
            fi->bbox[3 + k] = hi > fi->bbox[3 + k] ? hi : fi->bbox[3 + k];
        }
    st = svam__bvh_build(ctx, box, plc->nt, &fi->bvh);
    svam__free(ctx, box);
    return st;
}

static svam_status check_regions(svam_ctx *ctx, const svam_plc *plc)
{
    size_t i;
    for (i = 0; i < plc->nregions; i++) {
        const double *r = plc->regions + 5 * i;
        if (!all_finite(r, 5))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "PLC: region %lu has a non-finite value", (unsigned long)i);
        if (r[3] != floor(r[3]) || !(fabs(r[3]) < 2147483647.0))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "PLC: region %lu has attribute %g, which is not an int32 integer",
                              (unsigned long)i, r[3]);
    }
    for (i = 0; i < plc->nholes; i++)
        if (!all_finite(plc->holes + 3 * i, 3))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "PLC: hole point %lu has a non-finite coordinate",
                              (unsigned long)i);
    return SVAM_OK;
}

static svam_status check_marked_points(svam_ctx *ctx, const svam_plc *plc)
{
    facet_index fi;
    size_t i;
    svam_status st = build_facet_index(ctx, plc, &fi);
    if (st != SVAM_OK)
        return st;
    st = check_free_vertices(ctx, plc, &fi);
    for (i = 0; i < plc->nholes && st == SVAM_OK; i++)
        st = check_point_inside(ctx, plc, &fi, plc->holes + 3 * i, "hole", i);
    for (i = 0; i < plc->nregions && st == SVAM_OK; i++)
        st = check_point_inside(ctx, plc, &fi, plc->regions + 5 * i, "region", i);
    svam__bvh_free(ctx, &fi.bvh);
    return st;
}

svam_status svam__tet_check_plc(svam_ctx *ctx, const svam_plc *plc, int self_intersections)
{
    svam_status st;
    if (plc->nt == 0)
        return svam__fail(ctx, SVAM_E_BAD_MESH, "PLC: no facets");
    st = svam__tet_check_points(ctx, plc->V, plc->nv, "PLC");
    if (st == SVAM_OK)
        st = check_indices(ctx, plc);
    if (st == SVAM_OK)
        st = check_regions(ctx, plc);
    if (st == SVAM_OK)
        st = check_surface(ctx, plc, self_intersections);
    if (st == SVAM_OK)
        st = check_marked_points(ctx, plc);
    return st;
}

/* ---- TetGen's output --------------------------------------------------------------- */

int svam__tet_opposite(const uint32_t *q, const uint32_t *f)
{
    int k, j, missing = 4, hits = 0;
    for (k = 0; k < 4; k++) {
        int in = 0;
        for (j = 0; j < 3; j++)
            in |= q[k] == f[j];
        hits += in;
        if (!in)
            missing = k;
    }
    return hits == 3 ? missing : 4;
}

/* Face i of tet t must be face j of its neighbour o, and o must name t there. */
static svam_status check_twin(svam_ctx *ctx, const uint32_t *T, const uint32_t *N, size_t nt, size_t t,
                              int i)
{
    uint32_t o = N[4 * t + (size_t)i], f[3];
    int k, j;
    if (o >= nt || o == t)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen's neighbour %d of tet %lu is %lu (%lu tets)", i,
                          (unsigned long)t, (unsigned long)o, (unsigned long)nt);
    for (k = 0; k < 3; k++)
        f[k] = T[4 * t + (size_t)((i + 1 + k) & 3)];
    j = svam__tet_opposite(T + 4 * (size_t)o, f);
    if (j == 4)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen's neighbour %d of tet %lu, tet %lu, does not "
                          "have that face", i, (unsigned long)t, (unsigned long)o);
    if (N[4 * (size_t)o + (size_t)j] != t)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen's neighbour %d of tet %lu is tet %lu, whose "
                          "neighbour across that face is %lu", i, (unsigned long)t, (unsigned long)o,
                          (unsigned long)N[4 * (size_t)o + (size_t)j]);
    return SVAM_OK;
}

svam_status svam__tet_check_neighbors(svam_ctx *ctx, const uint32_t *T, const uint32_t *N, size_t nt)
{
    size_t t;
    int i;
    for (t = 0; t < nt; t++)
        for (i = 0; i < 4; i++)
            if (N[4 * t + (size_t)i] != UINT32_MAX) {
                svam_status st = check_twin(ctx, T, N, nt, t, i);
                if (st != SVAM_OK)
                    return st;
            }
    return SVAM_OK;
}
