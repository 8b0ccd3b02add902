/* tests/tet/test_tet.c — the TetGen shim: volumes, orientation, regions, interface and
 * boundary faces, size and quality bounds, every failure class (the test process must
 * survive each), the isolation of crashes, limits, allocation failures. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "svam/layers.h"
#include "svam/predicates.h"
#include "svam/tet.h"
#include "tet/internal.h"

#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- fixtures ----------------------------------------------------------------------- */

/* Axis box [lo, hi]^3 as 8 vertices (appended at V[3*base..]) and 12 outward triangles. */
static void box(double *V, uint32_t *T, uint32_t base, double lo, double hi)
{
    static const uint32_t tri[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                        {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    int i, k;
    for (i = 0; i < 8; i++) {
        V[3 * (base + i)] = (i == 1 || i == 2 || i == 5 || i == 6) ? hi : lo;
        V[3 * (base + i) + 1] = (i == 2 || i == 3 || i == 6 || i == 7) ? hi : lo;
        V[3 * (base + i) + 2] = i >= 4 ? hi : lo;
    }
    for (i = 0; i < 12; i++)
        for (k = 0; k < 3; k++)
            T[3 * i + k] = base + tri[i][k];
}

typedef struct cube_fixture {
    double V[28 * 3];
    uint32_t T[46 * 3];
    int32_t marker[46];
    double holes[3];
    double regions[10];
    svam_plc plc;
} cube_fixture;

static void unit_cube(cube_fixture *f)
{
    memset(f, 0, sizeof *f);
    box(f->V, f->T, 0, 0.0, 1.0);
    f->plc.V = f->V, f->plc.nv = 8, f->plc.T = f->T, f->plc.nt = 12;
}

/* The unit cube split by the plane x = 0.5 into two regions (attributes 5 and 9); the
 * 10 outer quads get marker 1, the internal square marker 7. */
static void split_cube(cube_fixture *f)
{
    static const double P[12][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1},
                                    {1, 1, 1}, {0, 1, 1}, {.5, 0, 0}, {.5, 1, 0}, {.5, 1, 1}, {.5, 0, 1}};
    static const uint32_t Q[11][4] = {{0, 8, 9, 3}, {8, 1, 2, 9}, {4, 11, 10, 7}, {11, 5, 6, 10},
                                      {0, 8, 11, 4}, {8, 1, 5, 11}, {3, 9, 10, 7}, {9, 2, 6, 10},
                                      {0, 3, 7, 4}, {1, 2, 6, 5}, {8, 9, 10, 11}};
    int q;
    memset(f, 0, sizeof *f);
    memcpy(f->V, P, sizeof P);
    for (q = 0; q < 11; q++) {
        uint32_t *t = f->T + 6 * q;
        t[0] = Q[q][0], t[1] = Q[q][1], t[2] = Q[q][2];
        t[3] = Q[q][0], t[4] = Q[q][2], t[5] = Q[q][3];
        f->marker[2 * q] = f->marker[2 * q + 1] = q == 10 ? 7 : 1;
    }
    f->regions[0] = 0.25, f->regions[1] = 0.5, f->regions[2] = 0.5, f->regions[3] = 5;
    f->regions[5] = 0.75, f->regions[6] = 0.5, f->regions[7] = 0.5, f->regions[8] = 9;
    f->plc.V = f->V, f->plc.nv = 12, f->plc.T = f->T, f->plc.nt = 22, f->plc.marker = f->marker;
    f->plc.regions = f->regions, f->plc.nregions = 2;
}

/* Box [0,3]^3 with the cavity [1,2]^3 as a hole (inner box inverted: both are closed). */
static void holed_box(cube_fixture *f)
{
    memset(f, 0, sizeof *f);
    box(f->V, f->T, 0, 0.0, 3.0);
    box(f->V, f->T + 36, 8, 1.0, 2.0);
    f->holes[0] = f->holes[1] = f->holes[2] = 1.5;
    f->plc.V = f->V, f->plc.nv = 16, f->plc.T = f->T, f->plc.nt = 24;
    f->plc.holes = f->holes, f->plc.nholes = 1;
}

/* ---- measures ------------------------------------------------------------------------ */

static const double *vtx(const svam_tetmesh *m, uint32_t i) { return m->V + 3 * (size_t)i; }

/* det[a; b; c] (rows), in floating point */
static double det3(const double *a, const double *b, const double *c)
{
    return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
           a[2] * (b[0] * c[1] - b[1] * c[0]);
}

static double tet_volume(const svam_tetmesh *m, size_t t)
{
    const uint32_t *q = m->T + 4 * t;
    const double *a = vtx(m, q[0]), *b = vtx(m, q[1]), *c = vtx(m, q[2]), *d = vtx(m, q[3]);
    double u[3], v[3], w[3];
    int k;
    for (k = 0; k < 3; k++)
        u[k] = b[k] - a[k], v[k] = c[k] - a[k], w[k] = d[k] - a[k];
    return det3(u, v, w) / 6.0;
}

/* centroid of tet t */
static void centroid(const svam_tetmesh *m, size_t t, double c[3])
{
    int i, k;
    c[0] = c[1] = c[2] = 0;
    for (i = 0; i < 4; i++)
        for (k = 0; k < 3; k++)
            c[k] += 0.25 * vtx(m, m->T[4 * t + i])[k];
}

static double total_volume(const svam_tetmesh *m, int region_only, int32_t region)
{
    double s = 0;
    size_t t;
    for (t = 0; t < m->nt; t++)
        if (!region_only || m->region[t] == region)
            s += tet_volume(m, t);
    return s;
}

static size_t negative_tets(const svam_tetmesh *m)
{
    size_t t, bad = 0;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *q = m->T + 4 * t;
        bad += svam_orient3d_sign(vtx(m, q[0]), vtx(m, q[1]), vtx(m, q[2]), vtx(m, q[3])) <= 0;
    }
    return bad;
}

/* Σ det[a, b, c]/6 over the faces with marker (or all faces when any_marker): the
 * volume the faces enclose when they are a closed outward surface. */
static double face_volume(const svam_tetmesh *m)
{
    double s = 0;
    size_t f;
    for (f = 0; f < m->nf; f++)
        s += det3(vtx(m, m->F[3 * f]), vtx(m, m->F[3 * f + 1]), vtx(m, m->F[3 * f + 2])) / 6.0;
    return s;
}

static double tri_area(const double *a, const double *b, const double *c)
{
    double u[3], v[3], n[3];
    int k;
    for (k = 0; k < 3; k++)
        u[k] = b[k] - a[k], v[k] = c[k] - a[k];
    n[0] = u[1] * v[2] - u[2] * v[1], n[1] = u[2] * v[0] - u[0] * v[2], n[2] = u[0] * v[1] - u[1] * v[0];
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

static double dist(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

/* Circumradius / shortest edge of tet t. */
static double radius_edge(const svam_tetmesh *m, size_t t)
{
    const uint32_t *q = m->T + 4 * t;
    const double *p[4];
    double A[3][3], rhs[3], det, x[3], r, e = HUGE_VAL;
    int i, j, k;
    for (i = 0; i < 4; i++)
        p[i] = vtx(m, q[i]);
    for (i = 0; i < 3; i++) {
        for (k = 0; k < 3; k++)
            A[i][k] = p[i + 1][k] - p[0][k];
        rhs[i] = 0.5 * (A[i][0] * A[i][0] + A[i][1] * A[i][1] + A[i][2] * A[i][2]);
    }
    det = A[0][0] * (A[1][1] * A[2][2] - A[1][2] * A[2][1]) - A[0][1] * (A[1][0] * A[2][2] - A[1][2] * A[2][0]) +
          A[0][2] * (A[1][0] * A[2][1] - A[1][1] * A[2][0]);
    for (k = 0; k < 3; k++) { /* Cramer's rule */
        double B[3][3];
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++)
                B[i][j] = j == k ? rhs[i] : A[i][j];
        x[k] = (B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0]) +
                B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0])) / det;
    }
    r = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (i = 0; i < 4; i++)
        for (j = i + 1; j < 4; j++)
            e = dist(p[i], p[j]) < e ? dist(p[i], p[j]) : e;
    return r / e;
}

/* ---- meshing ------------------------------------------------------------------------- */

TEST(tet_cube_volumes_sum_to_one_and_tets_are_positive)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tetmesh m;
    size_t t;
    int ok_region = 1;
    test_ctx_init(&ctx, &ta);
    unit_cube(&f);
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    CHECK(m.nt >= 5 && m.nv == 8);
    CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
    CHECK(negative_tets(&m) == 0);
    for (t = 0; t < m.nt; t++)
        ok_region &= m.region[t] == m.region[0];
    CHECK(ok_region);
    /* the boundary is the 12 input triangles, oriented out of the domain */
    CHECK(m.nf == 12);
    CHECK_NEAR(face_volume(&m), 1.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_internal_facet_splits_regions_of_half_volume_with_marked_faces)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tetmesh m;
    size_t t, i, n7 = 0;
    double area7 = 0, outer = 0;
    int on_plane = 1, sides = 1, known = 1;
    test_ctx_init(&ctx, &ta);
    split_cube(&f);
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    CHECK(negative_tets(&m) == 0);
    CHECK_NEAR(total_volume(&m, 1, 5), 0.5, 1e-12);
    CHECK_NEAR(total_volume(&m, 1, 9), 0.5, 1e-12);
    for (t = 0; t < m.nt; t++) {
        double c[3];
        centroid(&m, t, c);
        known &= m.region[t] == 5 || m.region[t] == 9;
        sides &= (m.region[t] == 5) == (c[0] < 0.5);
    }
    CHECK(known);
    CHECK(sides);
    for (i = 0; i < m.nf; i++) {
        const double *a = vtx(&m, m.F[3 * i]), *b = vtx(&m, m.F[3 * i + 1]), *c = vtx(&m, m.F[3 * i + 2]);
        if (m.fmarker[i] == 7) {
            /* out of region 5 (the smaller attribute, x < 0.5): normal along +x */
            double nx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
            n7++;
            area7 += tri_area(a, b, c);
            on_plane &= a[0] == 0.5 && b[0] == 0.5 && c[0] == 0.5 && nx > 0;
        } else {
            CHECK(m.fmarker[i] == 1);
            outer += det3(a, b, c) / 6.0;
        }
    }
    CHECK(n7 >= 2);
    CHECK(on_plane);
    CHECK_NEAR(area7, 1.0, 1e-12);
    CHECK_NEAR(outer, 1.0, 1e-12); /* the outer faces alone: a closed outward surface */
    svam_tetmesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_interface_faces_are_shared_by_tets_of_both_regions)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    size_t i, t, bad = 0, n7 = 0;
    svam_ctx_init(&ctx);
    split_cube(&f);
    svam_tet_options_init(&o);
    o.max_volume = 0.01;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    for (i = 0; i < m.nf; i++) {
        int seen5 = 0, seen9 = 0;
        if (m.fmarker[i] != 7)
            continue;
        n7++;
        for (t = 0; t < m.nt; t++) {
            int k, j, hits = 0;
            for (k = 0; k < 4; k++)
                for (j = 0; j < 3; j++)
                    hits += m.T[4 * t + k] == m.F[3 * i + j];
            if (hits == 3)
                seen5 |= m.region[t] == 5, seen9 |= m.region[t] == 9;
        }
        bad += !(seen5 && seen9);
    }
    CHECK(n7 > 2);
    CHECK(bad == 0);
    svam_tetmesh_free(&ctx, &m);
}

TEST(tet_box_with_cubic_hole_has_box_minus_hole_volume)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tetmesh m;
    size_t t;
    int outside_hole = 1;
    test_ctx_init(&ctx, &ta);
    holed_box(&f);
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    CHECK_NEAR(total_volume(&m, 0, 0), 27.0 - 1.0, 1e-12);
    CHECK(negative_tets(&m) == 0);
    for (t = 0; t < m.nt; t++) {
        double c[3];
        centroid(&m, t, c);
        outside_hole &= !(c[0] > 1 && c[0] < 2 && c[1] > 1 && c[1] < 2 && c[2] > 1 && c[2] < 2);
    }
    CHECK(outside_hole);
    /* outer box outward (+27) and the cavity's faces pointing into it (−1) */
    CHECK(m.nf == 24);
    CHECK_NEAR(face_volume(&m), 26.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_max_volume_bounds_every_tet)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    size_t t, over = 0;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    svam_tet_options_init(&o);
    o.max_volume = 1e-3;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    CHECK(m.nt >= 1000);
    for (t = 0; t < m.nt; t++)
        over += tet_volume(&m, t) > o.max_volume * 1.01;
    CHECK(over == 0);
    CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
    CHECK(negative_tets(&m) == 0);
    CHECK_NEAR(face_volume(&m), 1.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
}

TEST(tet_region_volume_bound_applies_only_in_its_region)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    size_t t, over = 0, n5 = 0, n9 = 0;
    double biggest9 = 0;
    svam_ctx_init(&ctx);
    split_cube(&f);
    f.regions[4] = 1e-3; /* region 5 only */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    for (t = 0; t < m.nt; t++) {
        if (m.region[t] == 5) {
            n5++;
            over += tet_volume(&m, t) > 1e-3 * 1.01;
        } else {
            n9++;
            biggest9 = tet_volume(&m, t) > biggest9 ? tet_volume(&m, t) : biggest9;
        }
    }
    CHECK(over == 0);
    CHECK(n5 >= 500);
    CHECK(n9 < n5 / 2);
    CHECK(biggest9 > 2e-3); /* the bound did not apply to region 9 */
    CHECK_NEAR(total_volume(&m, 1, 5), 0.5, 1e-12);
    svam_tetmesh_free(&ctx, &m);
}

TEST(tet_quality_bound_adds_tets_and_bounds_radius_edge_ratio)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh plain, good;
    size_t t, over = 0;
    double worst_plain = 0, worst = 0;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    svam_tet_options_init(&o);
    o.max_volume = 5e-3;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &plain), SVAM_OK);
    o.radius_edge_ratio = 1.3;
    o.min_dihedral = 10;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &good), SVAM_OK);
    CHECK(good.nt > plain.nt);
    for (t = 0; t < plain.nt; t++)
        worst_plain = radius_edge(&plain, t) > worst_plain ? radius_edge(&plain, t) : worst_plain;
    for (t = 0; t < good.nt; t++) {
        double q = radius_edge(&good, t);
        worst = q > worst ? q : worst;
        over += q > 1.3 * (1 + 1e-6);
    }
    CHECK_MSG(over == 0, "%lu of %lu tets above the bound (worst %g)", (unsigned long)over,
              (unsigned long)good.nt, worst);
    CHECK(worst < worst_plain);
    CHECK_NEAR(total_volume(&good, 0, 0), 1.0, 1e-12);
    svam_tetmesh_free(&ctx, &plain);
    svam_tetmesh_free(&ctx, &good);
}

static int same_triangle(const uint32_t *a, const uint32_t *b)
{
    int i, j, hits = 0;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            hits += a[i] == b[j];
    return hits == 3;
}

/* TetGen -Y refuses Steiner points on facets: the boundary stays the input triangles
 * (and, on a cube, that also blocks the volume refinement next to it). */
TEST(tet_preserve_boundary_keeps_the_input_triangles)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    size_t i, j, found = 0;
    svam_ctx_init(&ctx);
    holed_box(&f);
    svam_tet_options_init(&o);
    o.max_volume = 1e-2;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    CHECK(m.nf > 24);
    svam_tetmesh_free(&ctx, &m);
    o.preserve_boundary = 1;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    CHECK(m.nf == 24);
    for (i = 0; i < m.nf; i++)
        for (j = 0; j < f.plc.nt; j++)
            found += same_triangle(m.F + 3 * i, f.T + 3 * j);
    CHECK(found == 24);
    CHECK_NEAR(face_volume(&m), 26.0, 1e-12);
    CHECK_NEAR(total_volume(&m, 0, 0), 26.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
}

TEST(tet_in_process_run_gives_the_isolated_result)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh a, b;
    svam_ctx_init(&ctx);
    split_cube(&f);
    svam_tet_options_init(&o);
    o.max_volume = 1e-2;
    o.radius_edge_ratio = 1.5;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &a), SVAM_OK);
    o.isolate = 0;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &b), SVAM_OK);
    CHECK(a.nv == b.nv && a.nt == b.nt && a.nf == b.nf);
    if (a.nv == b.nv && a.nt == b.nt && a.nf == b.nf) {
        CHECK(memcmp(a.V, b.V, a.nv * 3 * sizeof(double)) == 0);
        CHECK(memcmp(a.T, b.T, a.nt * 4 * sizeof(uint32_t)) == 0);
        CHECK(memcmp(a.region, b.region, a.nt * sizeof(int32_t)) == 0);
        CHECK(memcmp(a.F, b.F, a.nf * 3 * sizeof(uint32_t)) == 0);
        CHECK(memcmp(a.fmarker, b.fmarker, a.nf * sizeof(int32_t)) == 0);
        CHECK(a.N && b.N && memcmp(a.N, b.N, a.nt * 4 * sizeof(uint32_t)) == 0);
    }
    svam_tetmesh_free(&ctx, &a);
    svam_tetmesh_free(&ctx, &b);
}

TEST(tet_free_vertices_inside_are_used_and_outside_are_kept_unreferenced)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    size_t i, uses = 0;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    f.V[24] = 0.5, f.V[25] = 0.25, f.V[26] = 0.5; /* vertex 8, in no facet */
    f.plc.nv = 9;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    CHECK(m.nv == 9 && memcmp(m.V, f.V, 9 * 3 * sizeof(double)) == 0);
    for (i = 0; i < 4 * m.nt; i++)
        uses += m.T[i] == 8;
    CHECK(uses >= 4);
    CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
    f.V[24] = 2.0; /* outside: TetGen leaves it out, svam keeps it (unreferenced) */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    CHECK(m.nv >= 9 && memcmp(m.V, f.V, 9 * 3 * sizeof(double)) == 0);
    for (i = 0, uses = 0; i < 4 * m.nt; i++)
        uses += m.T[i] == 8;
    CHECK(uses == 0);
    CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
    CHECK_NEAR(face_volume(&m), 1.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
}

/* Σ det[a,b,c]/6 over the faces with the given marker. */
static double marked_face_volume(const svam_tetmesh *m, int32_t marker)
{
    double s = 0;
    size_t f;
    for (f = 0; f < m->nf; f++)
        if (m->fmarker[f] == marker)
            s += det3(vtx(m, m->F[3 * f]), vtx(m, m->F[3 * f + 1]), vtx(m, m->F[3 * f + 2])) / 6.0;
    return s;
}

/* The SVAM set-up in small: a box split into two cells by an interface, one component
 * (a hole) in each cell, a region attribute per cell, a marker per kind of surface. */
TEST(tet_two_cells_with_a_component_each_mesh_like_the_svam)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    size_t i;
    double lo[2][3] = {{0.5, 0.5, 0.5}, {2.5, 0.5, 0.5}};
    int c, k;
    test_ctx_init(&ctx, &ta);
    split_cube(&f);
    for (i = 0; i < 12; i++)
        f.V[3 * i] *= 4, f.V[3 * i + 1] *= 2, f.V[3 * i + 2] *= 2;
    for (c = 0; c < 2; c++) {
        box(f.V, f.T + 66 + 36 * c, (uint32_t)(12 + 8 * c), 0.0, 1.0);
        for (i = 0; i < 8; i++)
            for (k = 0; k < 3; k++)
                f.V[3 * (12 + 8 * c + i) + k] += lo[c][k];
        for (i = 0; i < 12; i++)
            f.marker[22 + 12 * c + i] = 100 + c;
    }
    {
        double holes[6] = {1, 1, 1, 3, 1, 1};
        double regions[10] = {0.2, 1, 1, 5, 0, 3.8, 1, 1, 9, 0};
        f.plc.nv = 28, f.plc.nt = 46, f.plc.holes = holes, f.plc.nholes = 2;
        f.plc.regions = regions;
        svam_tet_options_init(&o);
        o.max_volume = 0.01, o.radius_edge_ratio = 1.4;
        CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    }
    CHECK(negative_tets(&m) == 0);
    CHECK_NEAR(total_volume(&m, 1, 5), 8.0 - 1.0, 1e-12); /* half the box minus a component */
    CHECK_NEAR(total_volume(&m, 1, 9), 8.0 - 1.0, 1e-12);
    CHECK_NEAR(marked_face_volume(&m, 1), 16.0, 1e-12);   /* outer box, outward */
    CHECK_NEAR(marked_face_volume(&m, 100), -1.0, 1e-12); /* into each component */
    CHECK_NEAR(marked_face_volume(&m, 101), -1.0, 1e-12);
    CHECK(m.nt > 1000);
    svam_tetmesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* ---- failure classes: each an error, and this process lives on ---------------------- */

static svam_status mesh_status(cube_fixture *f, svam_tetmesh *m, svam_ctx *ctx)
{
    svam_status st = svam_tet_mesh_plc(ctx, &f->plc, NULL, m);
    CHECK(m->nt == 0 && m->T == NULL && m->V == NULL);
    return st;
}

TEST(tet_self_intersecting_plc_is_refused)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tetmesh m;
    int i;
    test_ctx_init(&ctx, &ta);
    unit_cube(&f);
    box(f.V, f.T + 36, 8, 0.5, 1.5); /* a second cube overlapping the first */
    f.plc.nv = 16, f.plc.nt = 24;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "intersect") != NULL);
    /* a vertex pushed through the opposite face */
    unit_cube(&f);
    for (i = 0; i < 3; i++)
        f.V[3 * 6 + i] = -0.5;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_open_surface_is_refused)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tetmesh m;
    test_ctx_init(&ctx, &ta);
    unit_cube(&f);
    f.plc.nt = 11; /* one triangle missing */
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "open") != NULL);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_fewer_than_four_points_are_refused)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    f.plc.nv = 3, f.plc.nt = 1;
    f.T[0] = 0, f.T[1] = 1, f.T[2] = 2;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "at least 4") != NULL);
    CHECK_STATUS(svam_tet_delaunay(&ctx, f.V, 3, &m), SVAM_E_BAD_MESH);
    CHECK_STATUS(svam_tet_delaunay(&ctx, f.V, 0, &m), SVAM_E_BAD_MESH);
}

TEST(tet_coplanar_points_are_refused)
{
    svam_ctx ctx;
    svam_tetmesh m;
    double P[6 * 3];
    uint32_t T[2 * 3] = {0, 1, 2, 0, 2, 1};
    svam_plc plc;
    int i;
    svam_ctx_init(&ctx);
    for (i = 0; i < 6; i++) /* on the plane x + 2y - z = 1 */
        P[3 * i] = i, P[3 * i + 1] = i * i % 5, P[3 * i + 2] = P[3 * i] + 2 * P[3 * i + 1] - 1;
    memset(&plc, 0, sizeof plc);
    plc.V = P, plc.nv = 6, plc.T = T, plc.nt = 2;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &plc, NULL, &m), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "coplanar") != NULL);
    CHECK_STATUS(svam_tet_delaunay(&ctx, P, 6, &m), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "coplanar") != NULL);
    for (i = 0; i < 6; i++)
        P[3 * i] = P[3 * i + 1] = P[3 * i + 2] = i;
    CHECK_STATUS(svam_tet_delaunay(&ctx, P, 6, &m), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "collinear") != NULL);
}

TEST(tet_hole_point_outside_or_on_a_facet_is_refused)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tetmesh m;
    test_ctx_init(&ctx, &ta);
    holed_box(&f);
    f.holes[0] = 4.0; /* beyond the box */
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "outside") != NULL);
    f.holes[0] = 1.0; /* on the cavity's face x = 1 */
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "lies on facet") != NULL);
    f.holes[0] = NAN;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_hole_point_outside_an_l_shaped_domain_but_inside_its_box_is_refused)
{
    svam_ctx ctx;
    svam_tetmesh m;
    /* an L-shaped prism: the square [0,2]^2 minus [1,2]x[1,2], extruded along z */
    static const double V[12 * 3] = {0, 0, 0, 2, 0, 0, 2, 1, 0, 1, 1, 0, 1, 2, 0, 0, 2, 0,
                                     0, 0, 1, 2, 0, 1, 2, 1, 1, 1, 1, 1, 1, 2, 1, 0, 2, 1};
    uint32_t T[20 * 3];
    double hole[3] = {1.5, 1.5, 0.5};
    svam_plc plc;
    int i, n = 0;
    static const uint32_t bottom[4][3] = {{0, 3, 1}, {1, 3, 2}, {0, 5, 3}, {3, 5, 4}};
    svam_ctx_init(&ctx);
    for (i = 0; i < 4; i++) {
        T[3 * n] = bottom[i][0], T[3 * n + 1] = bottom[i][1], T[3 * n + 2] = bottom[i][2], n++;
        T[3 * n] = bottom[i][0] + 6, T[3 * n + 1] = bottom[i][2] + 6, T[3 * n + 2] = bottom[i][1] + 6, n++;
    }
    for (i = 0; i < 6; i++) {
        uint32_t a = (uint32_t)i, b = (uint32_t)(i + 1) % 6;
        T[3 * n] = a, T[3 * n + 1] = b, T[3 * n + 2] = b + 6, n++;
        T[3 * n] = a, T[3 * n + 1] = b + 6, T[3 * n + 2] = a + 6, n++;
    }
    memset(&plc, 0, sizeof plc);
    plc.V = V, plc.nv = 12, plc.T = T, plc.nt = (size_t)n;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &plc, NULL, &m), SVAM_OK);
    CHECK_NEAR(total_volume(&m, 0, 0), 3.0, 1e-12);
    svam_tetmesh_free(&ctx, &m);
    plc.holes = hole, plc.nholes = 1;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &plc, NULL, &m), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "outside") != NULL);
}

TEST(tet_nan_coordinate_is_refused)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    f.V[3 * 5 + 1] = NAN;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "vertex 5") != NULL);
    f.V[3 * 5 + 1] = HUGE_VAL;
    CHECK_STATUS(svam_tet_delaunay(&ctx, f.V, 8, &m), SVAM_E_INVALID_ARG);
}

TEST(tet_index_out_of_range_is_refused)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    f.T[3 * 7 + 2] = 8;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "facet 7") != NULL);
}

TEST(tet_degenerate_duplicate_facets_and_vertices_are_refused)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    unit_cube(&f); /* a facet repeating a vertex */
    f.T[3 * 12] = 0, f.T[3 * 12 + 1] = 0, f.T[3 * 12 + 2] = 1, f.plc.nt = 13;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    unit_cube(&f); /* the same facet twice */
    memcpy(f.T + 36, f.T, 3 * sizeof(uint32_t)), f.plc.nt = 13;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "duplicate") != NULL);
    unit_cube(&f); /* a second vertex at a corner's position */
    memcpy(f.V + 24, f.V, 3 * sizeof(double)), f.plc.nv = 9;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "duplicate vertices") != NULL);
    unit_cube(&f); /* a vertex in no facet, on the bottom face (TetGen crashes on it) */
    f.V[24] = 0.5, f.V[25] = 0.5, f.V[26] = 0.0, f.plc.nv = 9;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "vertex 8 is in no facet") != NULL);
    f.V[24] = 0.0, f.V[25] = 0.5, f.V[26] = 0.5; /* on an edge of two facets */
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_BAD_MESH);
}

TEST(tet_bad_options_and_region_attributes_are_refused)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    svam_tet_options_init(&o);
    o.radius_edge_ratio = 0.9; /* TetGen would not terminate */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_INVALID_ARG);
    svam_tet_options_init(&o);
    o.max_volume = NAN;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_INVALID_ARG);
    svam_tet_options_init(&o);
    o.struct_size = 0;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_INVALID_ARG);
    split_cube(&f);
    f.regions[3] = 2.5;
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "region 0") != NULL);
    split_cube(&f);
    f.regions[5] = 0.5; /* region point on the internal facet */
    CHECK_STATUS(mesh_status(&f, &m, &ctx), SVAM_E_INVALID_ARG);
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, NULL, NULL, &m), SVAM_E_INVALID_ARG);
}

/* ---- isolation and limits ------------------------------------------------------------ */

TEST(tet_crash_in_the_child_is_reported_as_tetgen_error)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    test_ctx_init(&ctx, &ta);
    unit_cube(&f);
    svam_tet_options_init(&o);
    o.debug_fault = 1;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_TETGEN);
    CHECK_MSG(strstr(ctx.message, "crashed") && strstr(ctx.message, "SIGSEGV"), "%s", ctx.message);
    o.debug_fault = 2;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_TETGEN);
    CHECK_MSG(strstr(ctx.message, "crashed") && strstr(ctx.message, "SIGABRT"), "%s", ctx.message);
    o.debug_fault = 3;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_TETGEN);
    CHECK_MSG(strstr(ctx.message, "status 3") != NULL, "%s", ctx.message);
    CHECK(m.nt == 0 && m.T == NULL);
    CHECK_NO_LEAKS(&ta);
    /* and the next run is unaffected */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_OK);
    svam_tetmesh_free(&ctx, &m);
}

TEST(tet_tetgen_error_on_unvalidated_input_is_contained)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    svam_status st;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    box(f.V, f.T + 36, 8, 0.5, 1.5);
    f.plc.nv = 16, f.plc.nt = 24;
    svam_tet_options_init(&o);
    o.validate = 0; /* TetGen itself meets the self-intersection */
    st = svam_tet_mesh_plc(&ctx, &f.plc, &o, &m);
    CHECK_MSG(st == SVAM_E_TETGEN, "%s: %s", svam_status_name(st), ctx.message);
    CHECK(m.nt == 0 && m.T == NULL);
}

TEST(tet_limits_refuse_meshes_that_are_too_big_or_too_slow)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    test_ctx_init(&ctx, &ta);
    unit_cube(&f);
    svam_tet_options_init(&o);
    o.max_volume = 1e-4, o.max_tets = 1000; /* refused before TetGen runs */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_LIMIT);
    svam_tet_options_init(&o);
    o.max_volume = 1e-3, o.max_tets = 1500; /* estimate 1000 passes; TetGen needs more */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_LIMIT);
    o.isolate = 0;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_LIMIT);
    svam_tet_options_init(&o);
    o.max_seconds = 1e-9;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_LIMIT);
    CHECK(strstr(ctx.message, "longer") != NULL);
#ifndef __SANITIZE_ADDRESS__ /* ASan's allocator aborts instead of failing */
    svam_tet_options_init(&o);
    o.max_volume = 1e-5, o.max_memory_mb = 40; /* about 300k tets: near 100 MiB */
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_E_LIMIT);
    CHECK_MSG(strstr(ctx.message, "40 MiB") != NULL, "%s", ctx.message);
#endif
    CHECK(m.nt == 0 && m.T == NULL);
    CHECK_NO_LEAKS(&ta);
}

static int cancel_now(void *user, const char *stage, double fraction)
{
    (void)user, (void)fraction;
    return strcmp(stage, "tetgen") == 0;
}

TEST(tet_progress_callback_cancels_the_run)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    ctx.progress = cancel_now;
    unit_cube(&f);
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_E_CANCELLED);
    CHECK(m.nt == 0);
}

TEST(tet_allocation_failure_at_every_step_leaks_nothing)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    long k, ok = 0, nomem = 0;
    test_ctx_init(&ctx, &ta);
    split_cube(&f);
    svam_tet_options_init(&o);
    o.max_volume = 0.05;
    for (k = 1; k < 400 && !ok; k++) {
        svam_status st;
        ta.fail_at = ta.total_allocs + k;
        st = svam_tet_mesh_plc(&ctx, &f.plc, &o, &m);
        ta.fail_at = 0;
        if (st == SVAM_OK) {
            ok = 1;
            CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
            svam_tetmesh_free(&ctx, &m);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(m.nt == 0 && m.T == NULL && m.F == NULL);
            nomem++;
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(ok);
    CHECK(nomem >= 5);
}

typedef struct mesh_job {
    cube_fixture f;
    svam_tet_options o;
    svam_ctx ctx;
    svam_tetmesh m;
    svam_status st;
} mesh_job;

static void *mesh_thread(void *arg)
{
    mesh_job *j = (mesh_job *)arg;
    j->st = svam_tet_mesh_plc(&j->ctx, &j->f.plc, &j->o, &j->m);
    return NULL;
}

TEST(tet_concurrent_runs_from_threads_give_identical_meshes)
{
    static mesh_job jobs[3];
    pthread_t th[3];
    int i;
    for (i = 0; i < 3; i++) {
        split_cube(&jobs[i].f);
        svam_tet_options_init(&jobs[i].o);
        jobs[i].o.max_volume = 2e-3, jobs[i].o.radius_edge_ratio = 1.4;
        svam_ctx_init(&jobs[i].ctx);
        CHECK(pthread_create(&th[i], NULL, mesh_thread, &jobs[i]) == 0);
#if defined(__SANITIZE_ADDRESS__)
        /* one at a time under ASan: GCC 12's sanitizer allocator takes no lock around
           fork, so a child forked while another thread is in malloc can wait forever on
           the inherited lock (glibc's malloc is fork-safe: the other builds overlap) */
        pthread_join(th[i], NULL);
#endif
    }
#if !defined(__SANITIZE_ADDRESS__)
    for (i = 0; i < 3; i++)
        pthread_join(th[i], NULL);
#endif
    for (i = 0; i < 3; i++)
        CHECK_STATUS(jobs[i].st, SVAM_OK);
    for (i = 1; i < 3; i++) {
        CHECK(jobs[i].m.nt == jobs[0].m.nt && jobs[i].m.nv == jobs[0].m.nv);
        if (jobs[i].m.nt == jobs[0].m.nt && jobs[i].m.nv == jobs[0].m.nv) {
            CHECK(memcmp(jobs[i].m.T, jobs[0].m.T, 4 * jobs[0].m.nt * sizeof(uint32_t)) == 0);
            CHECK(memcmp(jobs[i].m.V, jobs[0].m.V, 3 * jobs[0].m.nv * sizeof(double)) == 0);
        }
    }
    for (i = 0; i < 3; i++)
        svam_tetmesh_free(&jobs[i].ctx, &jobs[i].m);
}

/* ---- Delaunay ----------------------------------------------------------------------- */

static uint64_t rng_next(uint64_t *s)
{
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    return *s >> 11;
}

TEST(tet_delaunay_of_points_in_a_cube_fills_the_cube)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    const size_t n = 2000;
    double *P = (double *)malloc(n * 3 * sizeof(double));
    uint64_t s = 12345;
    size_t i, t, fail = 0;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 8; i++)
        P[3 * i] = (double)(i & 1), P[3 * i + 1] = (double)((i >> 1) & 1), P[3 * i + 2] = (double)(i >> 2);
    for (i = 8 * 3; i < n * 3; i++)
        P[i] = (double)rng_next(&s) / 9007199254740992.0;
    CHECK_STATUS(svam_tet_delaunay(&ctx, P, n, &m), SVAM_OK);
    CHECK(m.nv == n && memcmp(m.V, P, n * 3 * sizeof(double)) == 0);
    CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
    CHECK(negative_tets(&m) == 0);
    CHECK_NEAR(face_volume(&m), 1.0, 1e-12);
    /* empty spheres: no input point strictly inside a tet's circumsphere (sampled) */
    for (t = 0; t < m.nt; t += 7) {
        const uint32_t *q = m.T + 4 * t;
        for (i = 0; i < n; i += 3)
            fail += svam_insphere_sign(vtx(&m, q[0]), vtx(&m, q[1]), vtx(&m, q[2]), vtx(&m, q[3]), P + 3 * i) > 0;
    }
    CHECK(fail == 0);
    svam_tetmesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
    free(P);
}

TEST(tet_delaunay_leaves_duplicate_points_unreferenced)
{
    svam_ctx ctx;
    svam_tetmesh m;
    double P[10 * 3];
    size_t i;
    int used9 = 0;
    svam_ctx_init(&ctx);
    for (i = 0; i < 8; i++)
        P[3 * i] = (double)(i & 1), P[3 * i + 1] = (double)((i >> 1) & 1), P[3 * i + 2] = (double)(i >> 2);
    P[24] = P[25] = P[26] = 0.25;
    P[27] = P[28] = P[29] = 0.25;
    CHECK_STATUS(svam_tet_delaunay(&ctx, P, 10, &m), SVAM_OK);
    CHECK(m.nv == 10 && memcmp(m.V, P, sizeof P) == 0);
    CHECK(m.nv == 10);
    CHECK_NEAR(total_volume(&m, 0, 0), 1.0, 1e-12);
    for (i = 0; i < 4 * m.nt; i++)
        used9 += m.T[i] == 9;
    CHECK(used9 == 0);
    svam_tetmesh_free(&ctx, &m);
}

/* ---- neighbours ------------------------------------------------------------------- */

/* m->N is there and equals the adjacency svam_layers_tet_neighbors finds from T alone. */
static void check_neighbors_of(const svam_tetmesh *m)
{
    svam_ctx ctx;
    uint32_t *nb = NULL;
    size_t i, diff = 0, nbound = 0;
    svam_ctx_init(&ctx);
    CHECK(m->N != NULL);
    CHECK_STATUS(svam_layers_tet_neighbors(&ctx, m, &nb), SVAM_OK);
    for (i = 0; m->N && nb && i < 4 * m->nt; i++) {
        diff += m->N[i] != nb[i];
        nbound += m->N[i] == SVAM_LAYERS_NO_TET;
    }
    CHECK_MSG(diff == 0, "%zu of %zu neighbours differ", diff, 4 * m->nt);
    CHECK(nbound > 0);
    svam_layers_neighbors_free(&ctx, nb);
}

TEST(tet_neighbor_table_equals_the_face_adjacency_of_t)
{
    svam_ctx ctx;
    test_alloc ta;
    cube_fixture f;
    svam_tet_options o;
    svam_tetmesh m;
    double P[300 * 3];
    uint64_t s = 99;
    size_t i;
    test_ctx_init(&ctx, &ta);
    split_cube(&f); /* an internal facet: tets across it are still neighbours */
    svam_tet_options_init(&o);
    o.max_volume = 2e-3, o.radius_edge_ratio = 1.4;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    check_neighbors_of(&m);
    svam_tetmesh_free(&ctx, &m);
    holed_box(&f); /* the hole's tets are removed: faces around it have none */
    o.isolate = 0;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, &o, &m), SVAM_OK);
    check_neighbors_of(&m);
    svam_tetmesh_free(&ctx, &m);
    for (i = 0; i < 3 * 300; i++)
        P[i] = (double)rng_next(&s) / 9007199254740992.0;
    CHECK_STATUS(svam_tet_delaunay(&ctx, P, 300, &m), SVAM_OK);
    check_neighbors_of(&m);
    svam_tetmesh_free(&ctx, &m);
    CHECK(m.N == NULL);
    CHECK_NO_LEAKS(&ta);
}

TEST(tet_neighbor_check_refuses_asymmetric_and_mismatched_tables)
{
    /* two tets sharing face (1, 2, 3), and a third elsewhere sharing nothing */
    static const uint32_t T[12] = {0, 1, 2, 3, 4, 3, 2, 1, 5, 6, 7, 8};
    const uint32_t X = UINT32_MAX;
    uint32_t N[12] = {1, X, X, X, 0, X, X, X, X, X, X, X};
    svam_ctx ctx;
    svam_ctx_init(&ctx);
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_OK);
    N[4] = X; /* tet 0 names tet 1, tet 1 names nobody */
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_E_TETGEN);
    CHECK(strstr(ctx.message, "neighbour 0 of tet 0") != NULL);
    N[4] = 2; /* tet 1 names tet 2, which has no face (1, 2, 3) */
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_E_TETGEN);
    N[4] = 0, N[0] = 2;
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_E_TETGEN);
    CHECK(strstr(ctx.message, "does not have that face") != NULL);
    N[0] = 1, N[5] = 0; /* tet 0 across the wrong face of tet 1 */
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_E_TETGEN);
    N[5] = X, N[9] = 2; /* a tet as its own neighbour */
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_E_TETGEN);
    N[9] = 3; /* out of range */
    CHECK_STATUS(svam__tet_check_neighbors(&ctx, T, N, 3), SVAM_E_TETGEN);
    CHECK(strstr(ctx.message, "(3 tets)") != NULL);
}


/* ---- PLCs that made TetGen 1.5.0 fail: each now meshed by the retries ---------------- */

/* A .poly file as svam's PLC (triangular facets with markers, holes, no regions): lines
 * starting with '#' are comments. Arrays malloc'd into the caller's pointers. */
typedef struct poly_file {
    double *V, *holes;
    uint32_t *T;
    int32_t *marker;
    svam_plc plc;
} poly_file;

static char *next_line(FILE *f, char *buf, int size)
{
    while (fgets(buf, size, f))
        if (buf[0] != '#' && buf[0] != '\n')
            return buf;
    return NULL;
}

static int read_poly(const char *name, poly_file *p)
{
    char path[512], line[256];
    FILE *f;
    unsigned long nv, nt, nh, i, a, b, c, idx;
    int mk, ok = 1;
    memset(p, 0, sizeof *p);
    snprintf(path, sizeof path, "%s/data/tet/%s", test_srcdir(), name);
    f = fopen(path, "r");
    if (!f)
        return 0;
    ok = next_line(f, line, sizeof line) && sscanf(line, "%lu", &nv) == 1;
    p->V = ok ? (double *)malloc(3 * nv * sizeof *p->V) : NULL;
    for (i = 0; ok && i < nv; i++)
        ok = next_line(f, line, sizeof line) &&
             sscanf(line, "%lu %lf %lf %lf", &idx, p->V + 3 * i, p->V + 3 * i + 1, p->V + 3 * i + 2) == 4;
    ok = ok && next_line(f, line, sizeof line) && sscanf(line, "%lu", &nt) == 1;
    p->T = ok ? (uint32_t *)malloc(3 * nt * sizeof *p->T) : NULL;
    p->marker = ok ? (int32_t *)malloc(nt * sizeof *p->marker) : NULL;
    for (i = 0; ok && i < nt; i++) {
        ok = next_line(f, line, sizeof line) && sscanf(line, "%*d %*d %d", &mk) == 1 &&
             next_line(f, line, sizeof line) && sscanf(line, "3 %lu %lu %lu", &a, &b, &c) == 3;
        p->T[3 * i] = (uint32_t)a, p->T[3 * i + 1] = (uint32_t)b, p->T[3 * i + 2] = (uint32_t)c;
        p->marker[i] = mk;
    }
    ok = ok && next_line(f, line, sizeof line) && sscanf(line, "%lu", &nh) == 1;
    p->holes = ok ? (double *)malloc((3 * nh + 1) * sizeof *p->holes) : NULL;
    for (i = 0; ok && i < nh; i++)
        ok = next_line(f, line, sizeof line) &&
             sscanf(line, "%lu %lf %lf %lf", &idx, p->holes + 3 * i, p->holes + 3 * i + 1,
                    p->holes + 3 * i + 2) == 4;
    fclose(f);
    p->plc.V = p->V, p->plc.nv = nv, p->plc.T = p->T, p->plc.nt = nt, p->plc.marker = p->marker;
    p->plc.holes = p->holes, p->plc.nholes = nh;
    return ok;
}

static void poly_free(poly_file *p)
{
    free(p->V), free(p->T), free(p->marker), free(p->holes);
    memset(p, 0, sizeof *p);
}

/* describe_facet of the svam's markers: 1 a wall between cells, 2 the box, 10 + c a
 * component (user: the PLC) */
static void name_by_marker(void *user, size_t f, char *buf, size_t size)
{
    const svam_plc *plc = (const svam_plc *)user;
    int32_t mk = plc->marker[f];
    if (mk >= 10)
        snprintf(buf, size, "component %d (marker %d)", mk - 9, mk);
    else
        snprintf(buf, size, "%s (marker %d)", mk == 1 ? "the cell wall" : "the box", mk);
}

/* A failure message that says where: "TetGen failed near (x, y, z), where A comes
 * within d of B (... tightest ...)", A named with `name`; a vertex of the PLC and a
 * facet it is not on lie within d of the point, d/2 from it up to rounding. */
static void check_failure_place(svam_ctx *ctx, const svam_plc *plc, const char *name)
{
    double p[3], d, dv = HUGE_VAL, df = HUGE_VAL;
    const char *w = strstr(ctx->message, "TetGen failed near (");
    size_t i, f;
    int k;
    CHECK_MSG(w == ctx->message, "%s", ctx->message);
    CHECK_MSG(w && sscanf(w, "TetGen failed near (%lf, %lf, %lf), where", p, p + 1, p + 2) == 3,
              "%s", ctx->message);
    w = strstr(ctx->message, " comes within ");
    CHECK_MSG(w && sscanf(w, " comes within %lf of ", &d) == 1 && d > 0, "%s", ctx->message);
    CHECK_MSG(strstr(ctx->message, name) && strstr(ctx->message, "tightest"), "%s", ctx->message);
    if (!w)
        return;
    for (i = 0; i < plc->nv; i++) {
        double e = 0;
        for (k = 0; k < 3; k++)
            e += (plc->V[3 * i + k] - p[k]) * (plc->V[3 * i + k] - p[k]);
        dv = sqrt(e) < dv ? sqrt(e) : dv;
    }
    for (f = 0; f < plc->nt; f++) { /* distance to the facet's plane inside its box */
        const double *a = plc->V + 3 * plc->T[3 * f], *b = plc->V + 3 * plc->T[3 * f + 1],
                     *c = plc->V + 3 * plc->T[3 * f + 2];
        double n[3], len, s = 0, lo, hi;
        int in = 1;
        n[0] = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
        n[1] = (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]);
        n[2] = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (k = 0; k < 3; k++) {
            s += n[k] * (p[k] - a[k]) / len;
            lo = fmin(a[k], fmin(b[k], c[k])), hi = fmax(a[k], fmax(b[k], c[k]));
            in &= p[k] >= lo - d && p[k] <= hi + d;
        }
        if (in && fabs(s) < df)
            df = fabs(s);
    }
    CHECK_MSG(dv <= 0.51 * d + 1e-9 && df <= 0.51 * d + 1e-9, "vertex %g, facet %g from the point,"
              " d %g: %s", dv, df, d, ctx->message);
}

/* The PLC of two_boxes_gap_0.1.poly into p, meshed with its one failing switch set
 * (quality 1.6, single_try) into o: 1 when that failed as TetGen does (SVAM_E_TETGEN). */
static int gap_plc_fails_alone(svam_ctx *ctx, test_alloc *ta, poly_file *p, svam_tet_options *o)
{
    svam_tetmesh m;
    test_ctx_init(ctx, ta);
    if (!CHECK(read_poly("two_boxes_gap_0.1.poly", p)))
        return 0;
    svam_tet_options_init(o);
    o->radius_edge_ratio = 1.6;
    o->single_try = 1;
    CHECK_STATUS(svam_tet_mesh_plc(ctx, &p->plc, o, &m), SVAM_E_TETGEN);
    return 1;
}

/* The cells of two 5x5x2 mm boxes 0.1 mm apart: TetGen's quality refinement fails the
 * assertion insphere_s: oriB != 0.0 (the library build crashes) on it, alone; the
 * retries give a valid mesh of the box minus the two components. */
TEST(tet_plc_that_made_tetgen_assert_is_meshed_by_the_retries)
{
    svam_ctx ctx;
    test_alloc ta;
    poly_file p;
    svam_tet_options o;
    svam_tetmesh m;
    double lo[3], hi[3], box_volume = 1;
    size_t i;
    int k;
    if (!gap_plc_fails_alone(&ctx, &ta, &p, &o))
        return;
    CHECK_MSG(strstr(ctx.message, "crashed") != NULL, "%s", ctx.message);
    o.single_try = 0;
    CHECK_MSG(svam_tet_mesh_plc(&ctx, &p.plc, &o, &m) == SVAM_OK, "%s", ctx.message);
    for (k = 0; k < 3; k++)
        lo[k] = hi[k] = p.V[k];
    for (i = 0; i < p.plc.nv; i++)
        for (k = 0; k < 3; k++) {
            lo[k] = p.V[3 * i + k] < lo[k] ? p.V[3 * i + k] : lo[k];
            hi[k] = p.V[3 * i + k] > hi[k] ? p.V[3 * i + k] : hi[k];
        }
    for (k = 0; k < 3; k++)
        box_volume *= hi[k] - lo[k];
    CHECK(m.nt > 0);
    CHECK(negative_tets(&m) == 0);
    CHECK_NEAR(total_volume(&m, 0, 0), box_volume - 2 * 50.0, 1e-9 * box_volume);
    CHECK_NEAR(marked_face_volume(&m, 10), -50.0, 1e-9); /* each component, inward */
    CHECK_NEAR(marked_face_volume(&m, 11), -50.0, 1e-9);
    svam_tetmesh_free(&ctx, &m);
    poly_free(&p);
    CHECK_NO_LEAKS(&ta);
}

/* The same PLC on a one-rung ladder (single_try): the run that fails says where (TetGen
 * names no place when it asserts: the PLC's tightest one), with the facets named by
 * describe_facet, or by index and marker without it. */
TEST(tet_plc_failing_every_switch_set_names_the_place_and_facets)
{
    svam_ctx ctx;
    test_alloc ta;
    poly_file p;
    svam_tet_options o;
    svam_tetmesh m;
    if (!gap_plc_fails_alone(&ctx, &ta, &p, &o))
        return;
    check_failure_place(&ctx, &p.plc, "PLC facet ");
    CHECK_MSG(strstr(ctx.message, "(marker ") && strstr(ctx.message, "crashed"), "%s", ctx.message);
    o.describe_facet = name_by_marker;
    o.describe_user = &p.plc;
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &p.plc, &o, &m), SVAM_E_TETGEN);
    check_failure_place(&ctx, &p.plc, "the cell wall (marker 1)");
    CHECK_MSG(strstr(ctx.message, "of itself") || strstr(ctx.message, "of the box") ||
                  strstr(ctx.message, "of component") || strstr(ctx.message, "of the cell wall"),
              "%s", ctx.message);
    poly_free(&p);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(tet_cube_volumes_sum_to_one_and_tets_are_positive),
    T(tet_internal_facet_splits_regions_of_half_volume_with_marked_faces),
    T(tet_interface_faces_are_shared_by_tets_of_both_regions),
    T(tet_box_with_cubic_hole_has_box_minus_hole_volume),
    T(tet_max_volume_bounds_every_tet),
    T(tet_region_volume_bound_applies_only_in_its_region),
    T(tet_quality_bound_adds_tets_and_bounds_radius_edge_ratio),
    T(tet_preserve_boundary_keeps_the_input_triangles),
    T(tet_in_process_run_gives_the_isolated_result),
    T(tet_two_cells_with_a_component_each_mesh_like_the_svam),
    T(tet_free_vertices_inside_are_used_and_outside_are_kept_unreferenced),
    T(tet_self_intersecting_plc_is_refused),
    T(tet_open_surface_is_refused),
    T(tet_fewer_than_four_points_are_refused),
    T(tet_coplanar_points_are_refused),
    T(tet_hole_point_outside_or_on_a_facet_is_refused),
    T(tet_hole_point_outside_an_l_shaped_domain_but_inside_its_box_is_refused),
    T(tet_nan_coordinate_is_refused),
    T(tet_index_out_of_range_is_refused),
    T(tet_degenerate_duplicate_facets_and_vertices_are_refused),
    T(tet_bad_options_and_region_attributes_are_refused),
    T(tet_crash_in_the_child_is_reported_as_tetgen_error),
    T(tet_tetgen_error_on_unvalidated_input_is_contained),
    T(tet_limits_refuse_meshes_that_are_too_big_or_too_slow),
    T(tet_progress_callback_cancels_the_run),
    T(tet_allocation_failure_at_every_step_leaks_nothing),
    T(tet_concurrent_runs_from_threads_give_identical_meshes),
    T(tet_delaunay_of_points_in_a_cube_fills_the_cube),
    T(tet_delaunay_leaves_duplicate_points_unreferenced),
    T(tet_neighbor_table_equals_the_face_adjacency_of_t),
    T(tet_neighbor_check_refuses_asymmetric_and_mismatched_tables),
    T(tet_plc_that_made_tetgen_assert_is_meshed_by_the_retries),
    T(tet_plc_failing_every_switch_set_names_the_place_and_facets),
};

/* A build without TetGen: every case checks that the API says so. */
static int unsupported_main(void)
{
    svam_ctx ctx;
    cube_fixture f;
    svam_tetmesh m;
    svam_ctx_init(&ctx);
    unit_cube(&f);
    CHECK_STATUS(svam_tet_mesh_plc(&ctx, &f.plc, NULL, &m), SVAM_E_UNSUPPORTED);
    CHECK_STATUS(svam_tet_delaunay(&ctx, f.V, 8, &m), SVAM_E_UNSUPPORTED);
    CHECK(m.nt == 0);
    return test_failures != 0;
}

int main(int argc, char **argv)
{
    if (!svam_tet_available())
        return unsupported_main();
    return test_main(argc, argv, cases, N_CASES(cases));
}
