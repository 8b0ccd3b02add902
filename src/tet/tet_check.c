/* tet/tet_check.c — exact validation of point sets and piecewise linear complexes before
 * TetGen sees them (TetGen crashes or aborts instead of reporting most defects).
 * Based on: Shewchuk's exact orientation predicates (svam/predicates.h) and the exact
 * mesh diagnosis of svam/mesh.h (weld, edge uses, self-intersections); the PLC
 * conditions are those of Si, "TetGen" (ACM TOMS 2015), section 2. */
#include "internal.h"
#include "core/internal.h"
#include "svam/mesh.h"
#include "svam/predicates.h"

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

static svam_status check_point_inside(svam_ctx *ctx, const svam_plc *plc, const double *p,
                                      const char *kind, size_t idx, const double bbox[6])
{
    size_t t;
    int ax, dir, met[6] = {0, 0, 0, 0, 0, 0}, k;
    for (k = 0; k < 3; k++)
        if (!(p[k] > bbox[k] && p[k] < bbox[3 + k]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "PLC: %s point %lu (%g, %g, %g) is outside the surface's bounding box",
                              kind, (unsigned long)idx, p[0], p[1], p[2]);
    for (t = 0; t < plc->nt; t++) {
        const double *a = plc->V + 3 * (size_t)plc->T[3 * t], *b = plc->V + 3 * (size_t)plc->T[3 * t + 1],
                     *c = plc->V + 3 * (size_t)plc->T[3 * t + 2];
        int out_axes = 0, out_axis = 0;
        /* box filter: a ray along ax can only meet a triangle whose box holds p in the two
         * other coordinates, and p can only lie on it when the box holds p */
        for (k = 0; k < 3; k++)
            if ((p[k] < a[k] && p[k] < b[k] && p[k] < c[k]) || (p[k] > a[k] && p[k] > b[k] && p[k] > c[k]))
                out_axes++, out_axis = k;
        if (out_axes >= 2)
            continue;
        if (out_axes == 0 && on_triangle(a, b, c, p))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "PLC: %s point %lu (%g, %g, %g) lies on facet %lu",
                              kind, (unsigned long)idx, p[0], p[1], p[2], (unsigned long)t);
        for (ax = 0; ax < 3; ax++)
            for (dir = 0; dir < 2; dir++)
                if (!met[2 * ax + dir] && (out_axes == 0 || ax == out_axis))
                    met[2 * ax + dir] = ray_meets(a, b, c, p, ax, dir ? 1 : -1);
    }
    for (k = 0; k < 6; k++)
        if (!met[k])
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "PLC: %s point %lu (%g, %g, %g) is outside the surface (the ray along %c%c "
                              "meets no facet)",
                              kind, (unsigned long)idx, p[0], p[1], p[2], k % 2 ? '+' : '-', "xyz"[k / 2]);
    return SVAM_OK;
}

static void used_bbox(const svam_plc *plc, double bbox[6])
{
    size_t i;
    int k;
    for (k = 0; k < 3; k++)
        bbox[k] = HUGE_VAL, bbox[3 + k] = -HUGE_VAL;
    for (i = 0; i < 3 * plc->nt; i++)
        for (k = 0; k < 3; k++) {
            double x = plc->V[3 * (size_t)plc->T[i] + k];
            bbox[k] = x < bbox[k] ? x : bbox[k];
            bbox[3 + k] = x > bbox[3 + k] ? x : bbox[3 + k];
        }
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
    double bbox[6];
    size_t i;
    svam_status st = SVAM_OK;
    used_bbox(plc, bbox);
    for (i = 0; i < plc->nholes && st == SVAM_OK; i++)
        st = check_point_inside(ctx, plc, plc->holes + 3 * i, "hole", i, bbox);
    for (i = 0; i < plc->nregions && st == SVAM_OK; i++)
        st = check_point_inside(ctx, plc, plc->regions + 5 * i, "region", i, bbox);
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
