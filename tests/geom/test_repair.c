/* tests/geom/test_repair.c — the repairs that close broken meshes (svam_mesh_repair) and
 * the exact self-union (svam_csg_self_union): one small synthetic case per defect, each
 * asserting that the result is a valid solid by the diagnosis `svam check` uses, that every
 * original vertex lies within the weld tolerance of the result, and that a closed input's
 * volume changes by less than 1%; the refusals; allocation failures. */
#include "geom/internal.h"
#include "harness.h"
#include "mesh_gen.h"
#include "repair_util.h"
#include "svam/csg.h"
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/tet.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- helpers ---------------------------------------------------------------------- */

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* distance from p to triangle abc (closest point by regions, Ericson's construction) */
static double point_triangle_distance(const double *p, const double *a, const double *b,
                                      const double *c)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], q[3], d1, d2, d3, d4, d5, d6, va, vb, vc, v, w, den;
    int k;
    for (k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ac[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
        bp[k] = p[k] - b[k];
        cp[k] = p[k] - c[k];
    }
    d1 = dot3(ab, ap), d2 = dot3(ac, ap), d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d1 <= 0 && d2 <= 0)
        memcpy(q, a, sizeof q);
    else if (d3 >= 0 && d4 <= d3)
        memcpy(q, b, sizeof q);
    else if (d6 >= 0 && d5 <= d6)
        memcpy(q, c, sizeof q);
    else if ((vc = d1 * d4 - d3 * d2) <= 0 && d1 >= 0 && d3 <= 0) {
        v = d1 / (d1 - d3);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + v * ab[k];
    } else if ((vb = d5 * d2 - d1 * d6) <= 0 && d2 >= 0 && d6 <= 0) {
        w = d2 / (d2 - d6);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + w * ac[k];
    } else if ((va = d3 * d6 - d5 * d4) <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (k = 0; k < 3; k++)
            q[k] = b[k] + w * (c[k] - b[k]);
    } else {
        den = 1.0 / (va + vb + vc);
        v = vb * den;
        w = vc * den;
        for (k = 0; k < 3; k++)
            q[k] = a[k] + ab[k] * v + ac[k] * w;
    }
    for (k = 0; k < 3; k++)
        q[k] -= p[k];
    return sqrt(dot3(q, q));
}

/* the largest distance from a vertex of `in` (used by a triangle) to the surface `out` */
static double farthest_input_vertex(const svam_mesh *in, const svam_mesh *out)
{
    double worst = 0;
    size_t i, t;
    unsigned char *used = (unsigned char *)calloc(in->nv + 1, 1);
    for (i = 0; i < 3 * in->nt; i++)
        used[in->T[i]] = 1;
    for (i = 0; i < in->nv; i++) {
        double best = HUGE_VAL;
        if (!used[i])
            continue;
        for (t = 0; t < out->nt && best > 0; t++) {
            const uint32_t *f = out->T + 3 * t;
            double d = point_triangle_distance(in->V + 3 * i, out->V + 3 * (size_t)f[0],
                                               out->V + 3 * (size_t)f[1], out->V + 3 * (size_t)f[2]);
            best = d < best ? d : best;
        }
        worst = best > worst ? best : worst;
    }
    free(used);
    return worst;
}

static const unsigned ALL = SVAM_REPAIR_ALL | SVAM_REPAIR_WELD_NEAR;

/* ---- near-duplicate corner --------------------------------------------------------- */

TEST(repair_auto_weld_closes_a_block_with_a_corner_duplicated_a_hair_apart)
{
    gen_mesh g;
    const double size[3] = {10, 5, 3};
    svam_repair_report rr;
    svam_mesh_report before, after;
    svam_mesh out;
    uint32_t c = UINT32_MAX, copy;
    size_t t, moved = 0, i;
    gen_init(&g);
    gen_grid_box(&g, size, 2);
    for (i = 0; i < g.m.nv; i++)
        if (g.m.V[3 * i] == 10 && g.m.V[3 * i + 1] == 5 && g.m.V[3 * i + 2] == 3)
            c = (uint32_t)i;
    CHECK(c != UINT32_MAX);
    copy = gen_vertex(&g, 10 + 1e-5, 5, 3 - 1e-5);
    for (t = 0; t < g.m.nt && moved < 2; t++)
        for (i = 0; i < 3; i++)
            if (g.m.T[3 * t + i] == c) {
                g.m.T[3 * t + i] = copy;
                moved++;
            }
    before = diagnose_ok(&g.m);
    CHECK(before.boundary_edges == 4);
    /* an exact weld cannot close it */
    out = repair_ok(&g.m, SVAM_REPAIR_WELD | SVAM_REPAIR_DEGENERATE, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK(!svam_mesh_report_is_solid(&after));
    free_plain(&out);
    out = repair_ok(&g.m, ALL, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK_MSG(svam_mesh_report_is_solid(&after), "boundary %zu", after.boundary_edges);
    CHECK(rr.vertices_welded_near == 1);
    /* auto: 1e-3 of the median edge (2.5 .. 5 here), far above the hair, far below a feature */
    CHECK(rr.weld_tolerance_used > 1e-3 && rr.weld_tolerance_used < 1e-2);
    CHECK(farthest_input_vertex(&g.m, &out) <= rr.weld_tolerance_used);
    CHECK_NEAR(after.volume, 150.0, 1.5);
    free_plain(&out);
    gen_free(&g);
}

/* Split vertex v of the closed mesh g into v and a copy a hair away: half of its fan (in
 * order around v) moves to the copy and two needle triangles bridge the seam, so the mesh
 * stays closed with two needles more. 0 when v's fan is not a single disc. */
static int split_into_needles(gen_mesh *g, uint32_t v, double hair)
{
    uint32_t fan[16], cnt = 0, t, k, copy, first, cur;
    size_t nt = g->m.nt;
    /* the triangle after t around v (counter-clockwise): the one with edge v -> (t's
       corner before v) */
    first = UINT32_MAX;
    for (t = 0; t < nt && first == UINT32_MAX; t++)
        for (k = 0; k < 3; k++)
            if (g->m.T[3 * t + k] == v)
                first = t;
    cur = first;
    do {
        const uint32_t *f = g->m.T + 3 * (size_t)cur;
        uint32_t prev = 0, nxt = UINT32_MAX;
        for (k = 0; k < 3; k++)
            if (f[k] == v)
                prev = f[(k + 2) % 3];
        for (t = 0; t < nt && nxt == UINT32_MAX; t++)
            for (k = 0; k < 3; k++)
                if (g->m.T[3 * t + k] == v && g->m.T[3 * t + (k + 1) % 3] == prev)
                    nxt = t;
        if (cnt == 16 || nxt == UINT32_MAX)
            return 0;
        fan[cnt++] = cur;
        cur = nxt;
    } while (cur != first);
    if (cnt < 4)
        return 0;
    copy = gen_vertex(g, g->m.V[3 * v] + hair, g->m.V[3 * v + 1] + 0.5 * hair, g->m.V[3 * v + 2]);
    {
        uint32_t a_end = 0, a_start = 0, h = cnt / 2;
        for (t = h; t < cnt; t++)
            for (k = 0; k < 3; k++)
                if (g->m.T[3 * fan[t] + k] == v)
                    g->m.T[3 * fan[t] + k] = copy;
        /* seam 1: the corner after v in fan[h] (shared with fan[h-1]); seam 2: the corner
           after v in fan[0] (shared with fan[cnt-1]) */
        for (k = 0; k < 3; k++) {
            if (g->m.T[3 * fan[h] + k] == copy)
                a_end = g->m.T[3 * fan[h] + (k + 1) % 3];
            if (g->m.T[3 * fan[0] + k] == v)
                a_start = g->m.T[3 * fan[0] + (k + 1) % 3];
        }
        gen_triangle(g, v, a_end, copy);
        gen_triangle(g, copy, a_start, v);
    }
    return 1;
}

TEST(repair_auto_weld_collapses_many_needles_because_they_hold_no_area)
{
    gen_mesh g;
    const double size[3] = {4, 2, 2};
    svam_repair_report rr;
    svam_mesh_report before, after;
    svam_mesh out;
    size_t nt0, v, nv0, made = 0;
    gen_init(&g);
    gen_grid_box(&g, size, 8);
    nt0 = g.m.nt;
    nv0 = g.m.nv;
    for (v = 0; v < nv0; v += 3)
        made += (size_t)split_into_needles(&g, (uint32_t)v, 1e-6);
    before = diagnose_ok(&g.m);
    CHECK_MSG(before.boundary_edges == 0 && before.closed, "%zu boundary edges",
              before.boundary_edges);
    CHECK(before.triangles == nt0 + 2 * made);
    /* far more than 1% of the triangles collapse, next to none of the area */
    CHECK(2 * made > (nt0 + 2 * made) / 100 && made > 20);
    out = repair_ok(&g.m, ALL, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK_MSG(svam_mesh_report_is_solid(&after), "%zu boundary", after.boundary_edges);
    CHECK(rr.vertices_welded_near == made && rr.degenerate_removed == 2 * made);
    CHECK(out.nt == nt0);
    CHECK(farthest_input_vertex(&g.m, &out) <= rr.weld_tolerance_used);
    CHECK_NEAR(after.volume, 16.0, 1e-4);
    free_plain(&out);
    gen_free(&g);
}

/* ---- slivers and a missing triangle ------------------------------------------------ */

/* Dyadic grid box with nsliver exact zero-area triangles: on an edge p -> q of triangle
 * (p, q, x) the other side's (q, p, y) is split at the point m a quarter or half along
 * it, and the sliver (q, p, m) closes the gap: closed, but every sliver a defect. Then
 * triangle `missing` is removed (a hole of 3 edges). */
static void sliver_box(gen_mesh *g, int nsliver, size_t missing)
{
    const double size[3] = {4, 2, 2};
    unsigned char *used;
    size_t nt0, t, k, e, done = 0;
    gen_init(g);
    gen_grid_box(g, size, 4);
    nt0 = g->m.nt;
    used = (unsigned char *)calloc(nt0, 1);
    for (t = 0; t < nt0 && (int)done < nsliver; t += 3) {
        for (k = 0; k < 3 && (int)done < nsliver; k++) {
            uint32_t p = g->m.T[3 * t + k], q = g->m.T[3 * t + (k + 1) % 3], m, y;
            double s = (done % 2) ? 0.25 : 0.5;
            if (used[t])
                break;
            for (e = 0; e < nt0; e++) { /* the triangle running q -> p */
                const uint32_t *f = g->m.T + 3 * e;
                int j, hit = -1;
                for (j = 0; j < 3; j++)
                    if (f[j] == q && f[(j + 1) % 3] == p)
                        hit = j;
                if (hit < 0 || used[e])
                    continue;
                y = f[(hit + 2) % 3];
                m = gen_vertex(g, g->m.V[3 * p] + s * (g->m.V[3 * q] - g->m.V[3 * p]),
                               g->m.V[3 * p + 1] + s * (g->m.V[3 * q + 1] - g->m.V[3 * p + 1]),
                               g->m.V[3 * p + 2] + s * (g->m.V[3 * q + 2] - g->m.V[3 * p + 2]));
                used[t] = used[e] = 1;
                g->m.T[3 * e] = q, g->m.T[3 * e + 1] = m, g->m.T[3 * e + 2] = y;
                gen_triangle(g, m, p, y);
                gen_triangle(g, q, p, m);
                done++;
                break;
            }
        }
    }
    while (used[missing])
        missing++;
    CHECK((int)done == nsliver);
    memmove(g->m.T + 3 * missing, g->m.T + 3 * (missing + 1),
            3 * (g->m.nt - missing - 1) * sizeof(uint32_t));
    g->m.nt--;
    free(used);
}

TEST(repair_slivers_are_flipped_and_the_missing_triangle_filled_never_opening_the_mesh)
{
    gen_mesh g;
    svam_repair_report rr, rr2;
    svam_mesh_report before, after;
    svam_mesh out, out2;
    sliver_box(&g, 34, 1);
    before = diagnose_ok(&g.m);
    CHECK(before.boundary_edges == 3 && before.degenerate_triangles == 34);
    /* degenerate alone keeps it as closed as it was: 3 boundary edges, not 55 */
    out = repair_ok(&g.m, SVAM_REPAIR_WELD | SVAM_REPAIR_DEGENERATE, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK_MSG(after.boundary_edges == 3 && after.degenerate_triangles == 0, "%zu boundary, %zu "
              "degenerate", after.boundary_edges, after.degenerate_triangles);
    CHECK(rr.degenerate_flipped == 34 && rr.degenerate_collapsed == 0 && rr.degenerate_left == 0);
    CHECK(out.nt == g.m.nt); /* a flip keeps the count: nothing deleted */
    free_plain(&out);
    out = repair_ok(&g.m, ALL, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK_MSG(svam_mesh_report_is_solid(&after), "%zu boundary, %zu degenerate, %zu crossing",
              after.boundary_edges, after.degenerate_triangles, after.self_intersections);
    CHECK(rr.holes_found == 1 && rr.holes_filled == 1 && rr.hole[0].edges == 3);
    CHECK(rr.hole_triangles_added == 1 && out.nt == g.m.nt + 1);
    /* flips tile the neighbours exactly and the fill is the missing triangle: exact volume */
    CHECK(after.volume == 16.0);
    CHECK(farthest_input_vertex(&g.m, &out) == 0.0);
    /* deterministic: the same input gives the same mesh */
    out2 = repair_ok(&g.m, ALL, 0, 0, &rr2);
    CHECK(out2.nt == out.nt && out2.nv == out.nv);
    CHECK(memcmp(out.T, out2.T, 3 * out.nt * sizeof(uint32_t)) == 0);
    CHECK(memcmp(out.V, out2.V, 3 * out.nv * sizeof(double)) == 0);
    free_plain(&out);
    free_plain(&out2);
    gen_free(&g);
}

/* ---- holes ------------------------------------------------------------------------- */

/* a bumpy sphere 0.15 across (the scale of the decimated bunny): lumps of 10% */
static void bumpy_sphere(gen_mesh *g, int nlat, int nlon)
{
    const double c[3] = {0.01, -0.02, 0.03};
    size_t i;
    gen_init(g);
    gen_sphere(g, c, 0.075, nlat, nlon);
    for (i = 0; i < g->m.nv; i++) {
        double *p = g->m.V + 3 * i, d[3], r, f;
        int k;
        for (k = 0; k < 3; k++)
            d[k] = p[k] - c[k];
        r = sqrt(dot3(d, d));
        f = 1 + 0.1 * sin(30 * d[2]) * cos(40 * d[0]);
        for (k = 0; k < 3; k++)
            p[k] = c[k] + d[k] / r * 0.075 * f;
    }
}

/* remove the triangles with a vertex of index in [lo, hi) */
static size_t remove_around(gen_mesh *g, uint32_t lo, uint32_t hi)
{
    size_t t, n = 0, removed = 0;
    for (t = 0; t < g->m.nt; t++) {
        const uint32_t *f = g->m.T + 3 * t;
        int hit = 0, k;
        for (k = 0; k < 3; k++)
            hit |= f[k] >= lo && f[k] < hi;
        if (!hit)
            memmove(g->m.T + 3 * n++, f, 3 * sizeof(uint32_t));
        else
            removed++;
    }
    g->m.nt = n;
    return removed;
}

TEST(repair_holes_of_a_small_scan_are_filled_and_reported_per_hole)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh_report closed, before, after;
    svam_mesh out;
    const int nlat = 24, nlon = 32;
    size_t i, total_edges = 0;
    bumpy_sphere(&g, nlat, nlon);
    closed = diagnose_ok(&g.m);
    CHECK(svam_mesh_report_is_solid(&closed));
    /* the bottom pole's fan (a 32-edge hole) and the triangles around one vertex (a 6-edge
       hole), as a scan's base and a dropout */
    remove_around(&g, (uint32_t)g.m.nv - 1, (uint32_t)g.m.nv);
    remove_around(&g, 1 + 10 * nlon + 5, 1 + 10 * nlon + 6);
    before = diagnose_ok(&g.m);
    CHECK(before.boundary_edges == 38);
    /* an absolute 0.01 would weld the whole bunny away: refused with a message instead */
    {
        svam_ctx ctx;
        test_alloc ta;
        svam_repair_options o;
        svam_mesh bad;
        test_ctx_init(&ctx, &ta);
        svam_repair_options_init(&o);
        o.flags = ALL;
        o.weld_tolerance = 0.01;
        CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &bad, &rr), SVAM_E_BAD_MESH);
        CHECK_MSG(strstr(ctx.message, "weld tolerance 0.01") != NULL, "%s", ctx.message);
        CHECK(bad.nt == 0 && bad.V == NULL && rr.struct_size == 0);
        CHECK_NO_LEAKS(&ta);
    }
    out = repair_ok(&g.m, ALL, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK_MSG(svam_mesh_report_is_solid(&after), "%zu boundary %zu crossing",
              after.boundary_edges, after.self_intersections);
    CHECK(rr.holes_found == 2 && rr.holes_filled == 2 && rr.nholes_listed == 2);
    CHECK(rr.vertices_welded_near == 0 && rr.weld_tolerance_used < 1e-4);
    for (i = 0; i < rr.nholes_listed; i++) {
        CHECK(rr.hole[i].filled == 1 && rr.hole[i].area > 0);
        total_edges += rr.hole[i].edges;
    }
    CHECK(total_edges == 38);
    /* a loop of n edges takes n - 2 triangles */
    CHECK(rr.hole_triangles_added == 34 && out.nt == g.m.nt + 34);
    CHECK(farthest_input_vertex(&g.m, &out) == 0.0);
    CHECK_MSG(fabs(after.volume - closed.volume) < 0.01 * closed.volume, "%g vs %g",
              after.volume, closed.volume);
    free_plain(&out);
    /* holes=20: the 32-edge loop stays, reported; the mesh is not a solid */
    out = repair_ok(&g.m, ALL, 0, 20, &rr);
    after = diagnose_ok(&out);
    CHECK(!svam_mesh_report_is_solid(&after) && after.boundary_edges == 32);
    CHECK(rr.holes_found == 2 && rr.holes_filled == 1 && rr.largest_hole_left == 32);
    free_plain(&out);
    gen_free(&g);
}

/* ---- T-junctions ------------------------------------------------------------------- */

TEST(repair_tjunction_split_closes_a_crack_where_one_side_has_an_extra_vertex)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh_report before, after;
    svam_mesh out;
    size_t t;
    uint32_t a = UINT32_MAX, b = UINT32_MAX, m;
    const double size[3] = {1, 1, 1};
    gen_init(&g);
    gen_grid_box(&g, size, 1);
    /* the top face's triangle on edge (0,0,1)-(1,0,1) gets a vertex 1e-7 off that edge's
       middle; the front face keeps the whole edge */
    for (t = 0; t < g.m.nv; t++) {
        const double *p = g.m.V + 3 * t;
        if (p[1] == 0 && p[2] == 1)
            *(p[0] == 0 ? &a : &b) = (uint32_t)t;
    }
    m = gen_vertex(&g, 0.5, -1e-7, 1);
    for (t = 0; t < g.m.nt; t++) {
        uint32_t *f = g.m.T + 3 * t;
        int k;
        for (k = 0; k < 3; k++)
            if (f[k] == a && f[(k + 1) % 3] == b && g.m.V[3 * f[(k + 2) % 3] + 2] == 1) {
                uint32_t c = f[(k + 2) % 3];
                f[0] = a, f[1] = m, f[2] = c;
                gen_triangle(&g, m, b, c);
                break;
            }
    }
    before = diagnose_ok(&g.m);
    CHECK(before.boundary_edges == 3);
    out = repair_ok(&g.m, ALL | SVAM_REPAIR_TJUNCTIONS, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK_MSG(svam_mesh_report_is_solid(&after), "%zu boundary", after.boundary_edges);
    CHECK(rr.tjunctions_split == 1 && rr.holes_found == 0);
    CHECK(farthest_input_vertex(&g.m, &out) == 0.0);
    CHECK_NEAR(after.volume, 1.0, 1e-6);
    free_plain(&out);
    gen_free(&g);
}

/* ---- flipped faces ----------------------------------------------------------------- */

TEST(repair_flipped_faces_come_out_consistent_and_outward)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh_report before, after;
    svam_mesh out;
    const double size[3] = {2, 1, 0.5};
    size_t t;
    gen_init(&g);
    gen_grid_box(&g, size, 4);
    for (t = 0; t < g.m.nt; t += 9) {
        uint32_t x = g.m.T[3 * t + 1];
        g.m.T[3 * t + 1] = g.m.T[3 * t + 2];
        g.m.T[3 * t + 2] = x;
    }
    before = diagnose_ok(&g.m);
    CHECK(before.misoriented_edges > 0);
    out = repair_ok(&g.m, ALL, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&after) && after.volume == 1.0);
    CHECK(rr.triangles_flipped > 0 && rr.holes_found == 0);
    free_plain(&out);
    gen_free(&g);
}

/* ---- overlapping and self-crossing shells ------------------------------------------ */

/* unite m (after the repairs): solid, with the report */
static svam_mesh unite(const svam_mesh *m, svam_csg_union_report *ur)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh out, copy;
    test_ctx_init(&ctx, &ta);
    CHECK_MSG(svam_csg_self_union(&ctx, m, NULL, &out, ur) == SVAM_OK, "%s", ctx.message);
    copy.nv = out.nv;
    copy.nt = out.nt;
    copy.V = (double *)malloc(3 * out.nv * sizeof(double) + 1);
    copy.T = (uint32_t *)malloc(3 * out.nt * sizeof(uint32_t) + 1);
    memcpy(copy.V, out.V, 3 * out.nv * sizeof(double));
    memcpy(copy.T, out.T, 3 * out.nt * sizeof(uint32_t));
    svam_mesh_free(&ctx, &out);
    CHECK_NO_LEAKS(&ta);
    return copy;
}

/* the united solid is {winding number of the input > 0}: compare at sample points that
 * stay away from both surfaces (a cell-centred grid, offset off every face) */
static void check_winding_interior(const svam_mesh *in, const svam_mesh *out, int n)
{
    double box[6];
    int i, j, k, checked = 0, wrong = 0;
    svam_mesh_bbox(in, box);
    for (i = 0; i < n; i++)
        for (j = 0; j < n; j++)
            for (k = 0; k < n; k++) {
                double p[3], wi, wo;
                int c;
                const int ijk[3] = {i, j, k};
                for (c = 0; c < 3; c++)
                    p[c] = box[c] + (box[c + 3] - box[c]) * (ijk[c] + 0.5 + 0.0123 * (c + 1)) / n;
                wi = svam_mesh_winding_number(in, p);
                wo = svam_mesh_winding_number(out, p);
                if (fabs(wi - floor(wi + 0.5)) > 1e-3)
                    continue; /* on the surface */
                checked++;
                wrong += (wi > 0.5) != (fabs(wo - 1) < 1e-3) ||
                         (fabs(wo) > 1e-3 && fabs(wo - 1) > 1e-3);
            }
    CHECK_MSG(checked > n * n * n / 2 && wrong == 0, "%d of %d points wrong", wrong, checked);
}

TEST(repair_union_merges_two_overlapping_boxes_even_when_one_looks_like_a_hole)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_csg_union_report ur;
    svam_mesh_report after;
    svam_mesh fixed, out;
    size_t t;
    int inverted;
    for (inverted = 0; inverted < 2; inverted++) {
        gen_init(&g);
        gen_cube(&g, 0, 0, 0, 2, 0);
        gen_cube(&g, 1, 1, 1, 2, inverted); /* its corner is inside the first box */
        fixed = repair_ok(&g.m, ALL | SVAM_REPAIR_UNION, 0, 0, &rr);
        CHECK(rr.shells_crossing == 2 && rr.shells_flipped == (size_t)inverted);
        out = unite(&fixed, &ur);
        after = diagnose_ok(&out);
        CHECK(svam_mesh_report_is_solid(&after) && after.shells == 1);
        CHECK(ur.united == 1 && ur.shells_before == 2 && ur.shells_after == 1 &&
              ur.crossing_pairs > 0);
        CHECK_NEAR(after.volume, 15.0, 1e-9); /* 8 + 8 - 1 */
        CHECK(fabs(ur.volume_after - 15.0) < 1e-9 && ur.volume_before == 16.0);
        /* the corners inside the other box are gone; every corner of the result is on
           the input's surface */
        CHECK(farthest_input_vertex(&out, &g.m) <= ur.grid_step_used);
        check_winding_interior(&fixed, &out, 12);
        for (t = 0; t < out.nt; t++) /* every triangle on one of the boxes' faces */
            CHECK(out.V[3 * out.T[3 * t]] >= 0 && out.V[3 * out.T[3 * t]] <= 3);
        free_plain(&out);
        free_plain(&fixed);
        gen_free(&g);
    }
}

/* volume of the union of axis boxes {lo[3], hi[3]} by inclusion-exclusion (n <= 3) */
static double box_union_volume(const double (*b)[6], int n)
{
    double v = 0;
    unsigned mask;
    for (mask = 1; mask < (1u << n); mask++) {
        double lo[3] = {-1e300, -1e300, -1e300}, hi[3] = {1e300, 1e300, 1e300}, p = 1;
        int i, k, bits = 0;
        for (i = 0; i < n; i++)
            if (mask & (1u << i)) {
                bits++;
                for (k = 0; k < 3; k++) {
                    lo[k] = b[i][k] > lo[k] ? b[i][k] : lo[k];
                    hi[k] = b[i][k + 3] < hi[k] ? b[i][k + 3] : hi[k];
                }
            }
        for (k = 0; k < 3; k++)
            p *= hi[k] > lo[k] ? hi[k] - lo[k] : 0;
        v += bits % 2 ? p : -p;
    }
    return v;
}

TEST(repair_union_of_three_mutually_crossing_cubes_has_the_inclusion_exclusion_volume)
{
    const double box[3][6] = {{0, 0, 0, 2, 2, 2}, {1, 1, 1, 3, 3, 3}, {0.5, 1.5, 0.25, 2.5, 3.5, 2.25}};
    gen_mesh g;
    svam_repair_report rr;
    svam_csg_union_report ur;
    svam_mesh_report after;
    svam_mesh fixed, out;
    int i;
    gen_init(&g);
    for (i = 0; i < 3; i++)
        gen_cube(&g, box[i][0], box[i][1], box[i][2], 2, i == 1);
    fixed = repair_ok(&g.m, ALL | SVAM_REPAIR_UNION, 0, 0, &rr);
    CHECK(rr.shells_crossing == 3);
    out = unite(&fixed, &ur);
    after = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&after) && after.shells == 1 && ur.shells_before == 3);
    CHECK_NEAR(after.volume, box_union_volume(box, 3), 1e-9);
    check_winding_interior(&fixed, &out, 12);
    free_plain(&out);
    free_plain(&fixed);
    gen_free(&g);
}

TEST(repair_union_resolves_a_shell_crossing_itself_to_its_winding_interior)
{
    gen_mesh g;
    svam_csg_union_report ur;
    svam_mesh_report before, after;
    svam_mesh out;
    size_t i;
    const double size[3] = {2, 2, 2};
    gen_init(&g);
    gen_grid_box(&g, size, 1);
    for (i = 0; i < g.m.nv; i++) /* push the corner (2,2,2) through the box */
        if (g.m.V[3 * i] == 2 && g.m.V[3 * i + 1] == 2 && g.m.V[3 * i + 2] == 2) {
            g.m.V[3 * i] = -1;
            g.m.V[3 * i + 1] = g.m.V[3 * i + 2] = 1;
        }
    before = diagnose_ok(&g.m);
    CHECK(before.shells == 1 && before.closed && before.self_intersections > 0);
    out = unite(&g.m, &ur);
    after = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&after));
    CHECK(ur.united == 1 && ur.crossing_pairs == before.self_intersections);
    check_winding_interior(&g.m, &out, 14);
    CHECK(farthest_input_vertex(&out, &g.m) <= ur.grid_step_used);
    free_plain(&out);
    /* a valid solid comes back as it was, not snapped */
    gen_free(&g);
    gen_init(&g);
    gen_grid_box(&g, size, 2);
    out = unite(&g.m, &ur);
    CHECK(ur.united == 0 && out.nv == g.m.nv && out.nt == g.m.nt);
    CHECK(memcmp(out.V, g.m.V, 3 * g.m.nv * sizeof(double)) == 0);
    free_plain(&out);
    gen_free(&g);
}

TEST(repair_union_refuses_an_open_mesh_with_the_defect_named)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh out;
    svam_csg_union_report ur;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    g.m.nt--;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_csg_self_union(&ctx, &g.m, NULL, &out, &ur), SVAM_E_BAD_MESH);
    CHECK_MSG(strstr(ctx.message, "boundary edges") != NULL, "%s", ctx.message);
    CHECK(out.nt == 0 && out.V == NULL);
    CHECK_NO_LEAKS(&ta);
    gen_free(&g);
}

/* ---- non-manifold fans ------------------------------------------------------------- */

TEST(repair_cannot_fix_a_nonmanifold_fan_and_says_so)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh_report after;
    svam_mesh out;
    char text[SVAM_MESSAGE_SIZE];
    /* two cubes sharing only an edge: no weld, hole or flip changes that */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    gen_cube(&g, 1, 1, 0, 1, 0);
    out = repair_ok(&g.m, ALL, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK(!svam_mesh_report_is_solid(&after) && after.nonmanifold_edges == 1);
    svam_mesh_report_describe(&after, text, sizeof text);
    CHECK_MSG(strstr(text, "non-manifold") != NULL, "%s", text);
    free_plain(&out);
    gen_free(&g);
}

/* ---- allocation failures ----------------------------------------------------------- */

TEST(repair_new_steps_survive_every_allocation_failure)
{
    gen_mesh g;
    svam_repair_options o;
    svam_repair_report ref;
    sliver_box(&g, 6, 3);
    {   /* add a second, overlapping shell so every step has work */
        svam_mesh out;
        gen_cube(&g, 3.5, 1.5, 1.5, 1, 0);
        out = repair_ok(&g.m, ALL | SVAM_REPAIR_TJUNCTIONS | SVAM_REPAIR_UNION, 0, 0, &ref);
        CHECK(ref.degenerate_flipped == 6 && ref.holes_filled == 1 && ref.shells_crossing == 2);
        free_plain(&out);
    }
    svam_repair_options_init(&o);
    o.flags = ALL | SVAM_REPAIR_TJUNCTIONS | SVAM_REPAIR_UNION;
    repair_survives_allocation_failures(&g.m, &o, &ref, 100000);
    gen_free(&g);
}

TEST(repair_self_union_survives_every_allocation_failure)
{
    gen_mesh g;
    long k;
    int reached_ok = 0;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 2, 0);
    gen_cube(&g, 1, 1, 1, 2, 0);
    for (k = 1; k < 100000 && !reached_ok; k += 1) {
        svam_ctx ctx;
        test_alloc ta;
        svam_mesh out;
        svam_csg_union_report ur;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_csg_self_union(&ctx, &g.m, NULL, &out, &ur);
        if (st == SVAM_OK) {
            reached_ok = 1;
            CHECK(ur.united == 1 && fabs(ur.volume_after - 15) < 1e-9);
            svam_mesh_free(&ctx, &out);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(out.V == NULL && out.T == NULL);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(reached_ok);
    gen_free(&g);
}

/* random soups on a small integer grid (repeated vertices, collinear and coincident
 * triangles, coplanar overlaps, fans around one vertex): every repair returns a mesh whose
 * indices are in range, or refuses with a message; a result the diagnosis calls closed
 * and oriented goes through the self-union or is refused with a message. */
TEST(repair_survives_random_soups_on_a_grid)
{
    unsigned long long seed = 12345;
    int round;
    for (round = 0; round < 300; round++) {
        gen_mesh g;
        svam_ctx ctx;
        test_alloc ta;
        svam_repair_options o;
        svam_repair_report rr;
        svam_mesh out;
        svam_status st;
        int nv = 4 + round % 13, nt = 2 + round % 29, i;
        gen_init(&g);
        for (i = 0; i < nv; i++) {
            double p[3];
            int k;
            for (k = 0; k < 3; k++) {
                seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
                p[k] = (double)((seed >> 33) % 3);
            }
            gen_vertex(&g, p[0], p[1], p[2]);
        }
        for (i = 0; i < nt; i++) {
            uint32_t f[3];
            int k;
            for (k = 0; k < 3; k++) {
                seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
                f[k] = (uint32_t)((seed >> 33) % (unsigned long long)nv);
            }
            gen_triangle(&g, f[0], f[1], f[2]);
        }
        test_ctx_init(&ctx, &ta);
        svam_repair_options_init(&o);
        o.flags = ALL | SVAM_REPAIR_TJUNCTIONS | SVAM_REPAIR_UNION;
        o.max_hole_edges = 3 + (size_t)round % 20;
        st = svam_mesh_repair(&ctx, &g.m, &o, &out, &rr);
        CHECK_MSG(st == SVAM_OK || (st == SVAM_E_BAD_MESH && ctx.message[0]), "round %d: %s",
                  round, ctx.message);
        if (st == SVAM_OK) {
            svam_mesh_report r;
            size_t k;
            for (k = 0; k < 3 * out.nt; k++)
                CHECK(out.T[k] < out.nv);
            CHECK(svam_mesh_diagnose(&ctx, &out, NULL, &r) == SVAM_OK);
            if (r.closed && r.oriented && !svam_mesh_report_is_solid(&r)) {
                svam_mesh u;
                svam_csg_union_report ur;
                st = svam_csg_self_union(&ctx, &out, NULL, &u, &ur);
                CHECK_MSG(st == SVAM_OK || st == SVAM_E_BAD_MESH || st == SVAM_E_GEOMETRY,
                          "round %d: %s", round, ctx.message);
                if (st == SVAM_OK) {
                    CHECK(svam_mesh_diagnose(&ctx, &u, NULL, &r) == SVAM_OK);
                    CHECK_MSG(svam_mesh_report_is_solid(&r), "round %d", round);
                    svam_mesh_free(&ctx, &u);
                }
            }
            svam_mesh_free(&ctx, &out);
        }
        CHECK_NO_LEAKS(&ta);
        gen_free(&g);
    }
}

TEST(repair_rejects_bad_options)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    svam_repair_options o;
    svam_mesh out;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    test_ctx_init(&ctx, &ta);
    svam_repair_options_init(&o);
    o.flags = SVAM_REPAIR_HOLES;
    o.max_hole_edges = 2;
    CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &out, NULL), SVAM_E_INVALID_ARG);
    CHECK_MSG(strstr(ctx.message, "max_hole_edges") != NULL, "%s", ctx.message);
    o.max_hole_edges = 100;
    o.weld_fraction = 0;
    CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &out, NULL), SVAM_E_INVALID_ARG);
    o.weld_fraction = 1e-3;
    o.flags = 1u << 12;
    CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &out, NULL), SVAM_E_INVALID_ARG);
    CHECK(out.V == NULL);
    CHECK_NO_LEAKS(&ta);
    gen_free(&g);
}

/* ---- triangles flat up to rounding, as TetGen sees them ------------------------------ */

/* svam_tet_mesh_plc on the closed surface m alone, the caller's switches only: the sum
 * of the tets' volumes into *vol. */
static svam_status mesh_surface(svam_ctx *ctx, const svam_mesh *m, double *vol)
{
    svam_plc plc;
    svam_tet_options o;
    svam_tetmesh tm;
    svam_status st;
    size_t t;
    memset(&plc, 0, sizeof plc);
    plc.V = m->V, plc.nv = m->nv, plc.T = m->T, plc.nt = m->nt;
    svam_tet_options_init(&o);
    o.single_try = 1;
    st = svam_tet_mesh_plc(ctx, &plc, &o, &tm);
    *vol = 0;
    for (t = 0; !st && t < tm.nt; t++) {
        const uint32_t *q = tm.T + 4 * t;
        double u[3], v[3], w[3], n[3];
        int k;
        for (k = 0; k < 3; k++) {
            u[k] = tm.V[3 * q[1] + k] - tm.V[3 * q[0] + k];
            v[k] = tm.V[3 * q[2] + k] - tm.V[3 * q[0] + k];
            w[k] = tm.V[3 * q[3] + k] - tm.V[3 * q[0] + k];
        }
        n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
        *vol += dot3(n, w) / 6;
    }
    if (!st)
        svam_tetmesh_free(ctx, &tm);
    return st;
}

/* the repaired m (diagnosed as d) holds volume, and so do the tets TetGen makes of it */
static void check_volume_and_tets(svam_ctx *ctx, const svam_mesh *m, const svam_mesh_report *d,
                                  double volume)
{
    double vol = 0;
    CHECK_MSG(fabs(d->volume - volume) < 1e-9, "volume %.17g", d->volume);
    if (!svam_tet_available())
        return;
    CHECK_MSG(mesh_surface(ctx, m, &vol) == SVAM_OK, "%s", ctx->message);
    CHECK_MSG(fabs(vol - volume) < 1e-9, "tets hold %.17g", vol);
}

/* tests/data/repair/box_edge_cap.obj: a box whose edge carries a cap 1e-12 mm high. The
 * exact diagnosis calls it a valid solid, TetGen crashes on it (the corpus' DIP8 in
 * small); the degenerate repair flips the cap away (flat to 1e-8 of its size), moving the
 * surface by no more than the cap's height, and TetGen then meshes the box's volume. */
TEST(repair_a_cap_flat_up_to_rounding_is_flipped_and_tetgen_then_meshes_the_solid)
{
    svam_ctx ctx;
    svam_mesh m, out;
    svam_repair_report rr;
    svam_mesh_report before, after;
    char path[512];
    double vol = 0;
    svam_ctx_init(&ctx);
    snprintf(path, sizeof path, "%s/data/repair/box_edge_cap.obj", test_srcdir());
    if (!CHECK_MSG(svam_io_read_mesh(&ctx, path, NULL, &m) == SVAM_OK, "%s", ctx.message))
        return;
    before = diagnose_ok(&m);
    CHECK(svam_mesh_report_is_solid(&before) && before.degenerate_triangles == 0);
    if (svam_tet_available())
        CHECK_MSG(mesh_surface(&ctx, &m, &vol) == SVAM_E_TETGEN, "TetGen no longer crashes on "
                  "the cap: the regression test tests nothing (%s)", ctx.message);
    out = repair_ok(&m, SVAM_REPAIR_WELD | SVAM_REPAIR_DEGENERATE, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&after));
    CHECK_MSG(rr.degenerate_flipped == 1 && rr.degenerate_collapsed == 0 &&
              rr.degenerate_left == 0, "%zu flipped, %zu collapsed, %zu left",
              rr.degenerate_flipped, rr.degenerate_collapsed, rr.degenerate_left);
    CHECK(out.nt == m.nt && out.nv == m.nv); /* a flip: nothing deleted, nothing moved */
    CHECK(farthest_input_vertex(&m, &out) <= 1e-12);
    check_volume_and_tets(&ctx, &out, &after, 160);
    free_plain(&out);
    svam_mesh_free(&ctx, &m);
}

/* the smallest dot product of the unit normals of two triangles sharing an edge (-1: a
 * pair folded flat onto each other) */
static double flattest_fold(const svam_mesh *m)
{
    double worst = 1;
    size_t s, t;
    for (s = 0; s < m->nt; s++)
        for (t = s + 1; t < m->nt; t++) {
            const uint32_t *f = m->T + 3 * s, *g = m->T + 3 * t;
            double n[3], o[3];
            int i, j, shared = 0;
            for (i = 0; i < 3; i++)
                for (j = 0; j < 3; j++)
                    shared += f[i] == g[j];
            if (shared != 2)
                continue;
            svam__tri_cross(m->V + 3 * f[0], m->V + 3 * f[1], m->V + 3 * f[2], n);
            svam__tri_cross(m->V + 3 * g[0], m->V + 3 * g[1], m->V + 3 * g[2], o);
            worst = fmin(worst, dot3(n, o) / sqrt(dot3(n, n) * dot3(o, o)));
        }
    return worst;
}

/* tests/data/repair/box_folded_fill.obj: the only fill of a triangular hole folds flat
 * onto its neighbour (the hole's third corner lies inside it). The repair flips the
 * shared edge: a valid solid of the box's volume with no folded pair, which TetGen
 * meshes. */
TEST(repair_a_hole_fill_folded_onto_its_neighbour_is_flipped_flat)
{
    svam_ctx ctx;
    svam_mesh m, out;
    svam_repair_report rr;
    svam_mesh_report after;
    char path[512];
    svam_ctx_init(&ctx);
    snprintf(path, sizeof path, "%s/data/repair/box_folded_fill.obj", test_srcdir());
    if (!CHECK_MSG(svam_io_read_mesh(&ctx, path, NULL, &m) == SVAM_OK, "%s", ctx.message))
        return;
    out = repair_ok(&m, ALL | SVAM_REPAIR_UNION, 0, 0, &rr);
    after = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&after));
    CHECK(rr.holes_filled == 1 && rr.hole_triangles_added == 1 && out.nt == m.nt + 1);
    CHECK_MSG(rr.degenerate_flipped == 1, "%zu flipped", rr.degenerate_flipped);
    CHECK_MSG(flattest_fold(&out) > -0.5, "a folded pair is left (cos %.17g)", flattest_fold(&out));
    CHECK(farthest_input_vertex(&m, &out) == 0.0);
    check_volume_and_tets(&ctx, &out, &after, 160);
    free_plain(&out);
    svam_mesh_free(&ctx, &m);
}

static const test_case cases[] = {
    T(repair_auto_weld_closes_a_block_with_a_corner_duplicated_a_hair_apart),
    T(repair_auto_weld_collapses_many_needles_because_they_hold_no_area),
    T(repair_slivers_are_flipped_and_the_missing_triangle_filled_never_opening_the_mesh),
    T(repair_holes_of_a_small_scan_are_filled_and_reported_per_hole),
    T(repair_tjunction_split_closes_a_crack_where_one_side_has_an_extra_vertex),
    T(repair_flipped_faces_come_out_consistent_and_outward),
    T(repair_union_merges_two_overlapping_boxes_even_when_one_looks_like_a_hole),
    T(repair_union_of_three_mutually_crossing_cubes_has_the_inclusion_exclusion_volume),
    T(repair_union_resolves_a_shell_crossing_itself_to_its_winding_interior),
    T(repair_union_refuses_an_open_mesh_with_the_defect_named),
    T(repair_cannot_fix_a_nonmanifold_fan_and_says_so),
    T(repair_new_steps_survive_every_allocation_failure),
    T(repair_self_union_survives_every_allocation_failure),
    T(repair_survives_random_soups_on_a_grid),
    T(repair_rejects_bad_options),
    T(repair_a_cap_flat_up_to_rounding_is_flipped_and_tetgen_then_meshes_the_solid),
    T(repair_a_hole_fill_folded_onto_its_neighbour_is_flipped_flat),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
