/* tests/geom/test_round.c — svam_mesh_round_float32: rounding solids to float32 keeps
 * them solids (closed, manifold, no self-intersections), shared surfaces stay shared, a
 * float-exact mesh is left as it is, allocation failures leak nothing. */
#include "harness.h"
#include "svam/mesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The y coordinates of the fold: f0 is a float near 0.1 and u its ulp. The top-face
 * edge c0 c1 runs from y = f0 + 0.51u (rounds up) to y = f0 - 0.49u (rounds down), so
 * its midpoint rises by about u/2 in the rounding, while the fan centre P, 0.01u above
 * that midpoint, rounds down to f0: the needle (c0, c1, P) folds over. */
static void fold_ys(double *y0, double *y1, double *yp)
{
    float f0 = 0.1f;
    double u = (double)nextafterf(f0, 1.0f) - (double)f0;
    *y0 = (double)f0 + 0.51 * u;
    *y1 = (double)f0 - 0.49 * u;
    *yp = (double)f0 + 0.02 * u;
}

/* A prism z in [z0, z1] over the quad c0 (0, y0), c1 (30, y1), c2 (30, 30), c3 (0, 30);
 * the face at z = fan_z is a fan of 4 triangles around P = (15, yp), the other cap two
 * triangles. Outward CCW. Vertices: 0-3 bottom corners, 4-7 top corners, 8 = P. */
static void prism(svam_mesh *m, double y0, double y1, double yp, double z0, double z1, int fan_on_top)
{
    static const uint32_t sides[24] = {0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5,
                                       2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
    double cx[4] = {0, 30, 30, 0}, cy[4];
    uint32_t *T;
    double *V;
    size_t t = 0;
    int i;
    cy[0] = y0, cy[1] = y1, cy[2] = 30, cy[3] = 30;
    m->nv = 9, m->nt = 14;
    m->V = V = (double *)malloc(9 * 3 * sizeof *V);
    m->T = T = (uint32_t *)malloc(14 * 3 * sizeof *T);
    for (i = 0; i < 4; i++) {
        V[3 * i] = V[3 * (i + 4)] = cx[i];
        V[3 * i + 1] = V[3 * (i + 4) + 1] = cy[i];
        V[3 * i + 2] = z0, V[3 * (i + 4) + 2] = z1;
    }
    V[24] = 15, V[25] = yp, V[26] = fan_on_top ? z1 : z0;
    memcpy(T, sides, sizeof sides);
    t = 8;
    if (fan_on_top) { /* top fan around P (CCW from +z), bottom two triangles (CW) */
        for (i = 0; i < 4; i++, t++)
            T[3 * t] = (uint32_t)(4 + i), T[3 * t + 1] = (uint32_t)(4 + (i + 1) % 4), T[3 * t + 2] = 8;
        T[3 * t] = 0, T[3 * t + 1] = 2, T[3 * t + 2] = 1, t++;
        T[3 * t] = 0, T[3 * t + 1] = 3, T[3 * t + 2] = 2;
    } else { /* bottom fan around P (CW from +z), top two triangles */
        for (i = 0; i < 4; i++, t++)
            T[3 * t] = (uint32_t)((i + 1) % 4), T[3 * t + 1] = (uint32_t)i, T[3 * t + 2] = 8;
        T[3 * t] = 4, T[3 * t + 1] = 5, T[3 * t + 2] = 6, t++;
        T[3 * t] = 4, T[3 * t + 1] = 6, T[3 * t + 2] = 7;
    }
}

static double dist2p(const double *a, const double *b)
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
           (a[2] - b[2]) * (a[2] - b[2]);
}

static void free_plain(svam_mesh *m)
{
    free(m->V);
    free(m->T);
    memset(m, 0, sizeof *m);
}

static int is_solid(svam_ctx *ctx, const svam_mesh *m, svam_mesh_report *r)
{
    return svam_mesh_diagnose(ctx, m, NULL, r) == SVAM_OK && svam_mesh_report_is_solid(r);
}

static int float_exact(const svam_mesh *m)
{
    size_t i;
    for (i = 0; i < 3 * m->nv; i++)
        if ((double)(float)m->V[i] != m->V[i])
            return 0;
    return 1;
}

/* Moves its arrays into ctx-owned ones (svam_mesh_round_float32 frees with ctx). */
static void to_ctx(svam_ctx *ctx, svam_mesh *m)
{
    svam_mesh c;
    CHECK_STATUS(svam_mesh_copy(ctx, m, &c), SVAM_OK);
    free_plain(m);
    *m = c;
}

TEST(round_float32_folded_needle_is_collapsed_and_the_solid_stays_valid)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, naive;
    svam_mesh_report r;
    svam_round_report rr;
    double y0, y1, yp, v0;
    size_t i;
    test_ctx_init(&ctx, &ta);
    fold_ys(&y0, &y1, &yp);
    prism(&m, y0, y1, yp, 0, 10, 1);
    CHECK(is_solid(&ctx, &m, &r));
    v0 = r.volume;
    /* the oracle of the fold: rounding alone breaks the mesh */
    prism(&naive, y0, y1, yp, 0, 10, 1);
    for (i = 0; i < 3 * naive.nv; i++)
        naive.V[i] = (double)(float)naive.V[i];
    CHECK(!is_solid(&ctx, &naive, &r));
    CHECK(r.self_intersections > 0 || r.degenerate_triangles > 0);
    free_plain(&naive);

    to_ctx(&ctx, &m);
    memset(&rr, 0, sizeof rr);
    rr.struct_size = sizeof rr;
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, &rr), SVAM_OK);
    /* P's rounding turned the needle over: P goes to a neighbouring float point instead
     * (a nudge), or, where none is right, the needle's edge collapses */
    CHECK(rr.edges_collapsed + rr.vertices_nudged >= 1 && rr.passes >= 2);
    CHECK(float_exact(&m));
    CHECK_MSG(is_solid(&ctx, &m, &r), "after rounding: si %lu deg %lu nm %lu",
              (unsigned long)r.self_intersections, (unsigned long)r.degenerate_triangles,
              (unsigned long)r.nonmanifold_edges);
    if (rr.vertices_nudged) /* P stays, one float step off its nearest */
        CHECK(m.nt == 14 && m.nv == 9);
    else /* P is gone: the top is two triangles */
        CHECK(m.nt == 12 && m.nv == 8);
    CHECK_NEAR(r.volume, v0, 1e-6 * v0);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* Is triangle b of m the triangle p[0..2] with the opposite orientation? */
static int reversed_triangle(const double *const p[3], const svam_mesh *m, size_t b)
{
    const double *q[3];
    int j;
    for (j = 0; j < 3; j++)
        q[j] = m->V + 3 * (size_t)m->T[3 * b + (size_t)j];
    for (j = 0; j < 3; j++) /* p0 p1 p2 = q_j q_{j-1} q_{j-2} */
        if (!memcmp(p[0], q[j], 24) && !memcmp(p[1], q[(j + 2) % 3], 24) &&
            !memcmp(p[2], q[(j + 1) % 3], 24))
            return 1;
    return 0;
}

/* Two prisms stacked on the fan face: rounded together, the fan is collapsed in both
 * alike, so the face they share is the same triangles (opposite orientation). */
TEST(round_float32_shared_face_of_two_solids_stays_shared)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m[2];
    svam_mesh_report r;
    double y0, y1, yp;
    int k, shared = 0, on_face = 0;
    size_t a;
    test_ctx_init(&ctx, &ta);
    fold_ys(&y0, &y1, &yp);
    prism(&m[0], y0, y1, yp, 0, 10, 1);
    prism(&m[1], y0, y1, yp, 10, 20, 0);
    for (k = 0; k < 2; k++) {
        CHECK(is_solid(&ctx, &m[k], &r));
        to_ctx(&ctx, &m[k]);
    }
    CHECK_STATUS(svam_mesh_round_float32(&ctx, m, 2, NULL), SVAM_OK);
    for (k = 0; k < 2; k++) {
        CHECK(float_exact(&m[k]));
        CHECK(is_solid(&ctx, &m[k], &r));
    }
    /* every triangle of m0 at z = 10 appears reversed in m1 */
    for (a = 0; a < m[0].nt; a++) {
        const double *p[3];
        int j, on = 1;
        size_t b;
        for (j = 0; j < 3; j++)
            p[j] = m[0].V + 3 * (size_t)m[0].T[3 * a + (size_t)j], on &= p[j][2] == 10;
        if (!on)
            continue;
        on_face++;
        for (b = 0; b < m[1].nt; b++)
            if (reversed_triangle(p, &m[1], b)) {
                shared++;
                break;
            }
    }
    /* two when P collapsed, four when it was nudged: all of them shared */
    CHECK_MSG(shared == on_face && on_face >= 2, "%d shared triangles at z = 10, wanted %d",
              shared, on_face);
    svam_mesh_free(&ctx, &m[0]);
    svam_mesh_free(&ctx, &m[1]);
    CHECK_NO_LEAKS(&ta);
}

TEST(round_float32_leaves_a_float_exact_solid_as_it_is)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, ref;
    svam_round_report rr;
    test_ctx_init(&ctx, &ta);
    prism(&m, 0.25, 0.5, 1.0, 0, 10, 1);
    prism(&ref, 0.25, 0.5, 1.0, 0, 10, 1);
    to_ctx(&ctx, &m);
    rr.struct_size = sizeof rr;
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, &rr), SVAM_OK);
    CHECK(rr.edges_collapsed == 0 && rr.passes == 1);
    CHECK(m.nt == ref.nt && m.nv == ref.nv);
    CHECK(!memcmp(m.T, ref.T, 3 * ref.nt * sizeof *ref.T));
    CHECK(!memcmp(m.V, ref.V, 3 * ref.nv * sizeof *ref.V));
    free_plain(&ref);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* Append to m (malloc'd arrays) a square pyramid with its apex at a (a vertex of its
 * own) and its base, of half-width h, at height dz above the apex (below when dz < 0);
 * outward. */
static void add_pyramid(svam_mesh *m, const double a[3], double h, double dz)
{
    static const double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
    uint32_t v0 = (uint32_t)m->nv, t = (uint32_t)m->nt, i, up = dz > 0;
    m->V = (double *)realloc(m->V, 3 * (m->nv + 5) * sizeof(double));
    m->T = (uint32_t *)realloc(m->T, 3 * (m->nt + 6) * sizeof(uint32_t));
    memcpy(m->V + 3 * v0, a, 3 * sizeof(double));
    for (i = 0; i < 4; i++) {
        m->V[3 * (v0 + 1 + i)] = a[0] + h * corner[i][0];
        m->V[3 * (v0 + 1 + i) + 1] = a[1] + h * corner[i][1];
        m->V[3 * (v0 + 1 + i) + 2] = a[2] + dz;
    }
    for (i = 0; i < 4; i++, t++) { /* sides: apex, then the base edge against its normal */
        uint32_t b0 = v0 + 1 + i, b1 = v0 + 1 + (i + 1) % 4;
        m->T[3 * t] = v0;
        m->T[3 * t + 1] = up ? b1 : b0;
        m->T[3 * t + 2] = up ? b0 : b1;
    }
    m->T[3 * t] = v0 + 1, m->T[3 * t + 1] = up ? v0 + 2 : v0 + 3, m->T[3 * t + 2] = up ? v0 + 3 : v0 + 2;
    t++;
    m->T[3 * t] = v0 + 1, m->T[3 * t + 1] = up ? v0 + 3 : v0 + 4, m->T[3 * t + 2] = up ? v0 + 4 : v0 + 3;
    m->nv += 5;
    m->nt += 6;
}

TEST(round_float32_tip_touching_a_face_gets_a_vertex_of_its_own_off_the_face)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    svam_mesh_report r;
    svam_round_report rr;
    const double apex[3] = {15, 15, 10};
    size_t i, on_face = 0, above = 0;
    test_ctx_init(&ctx, &ta);
    prism(&m, 0, 0, 15, 0, 10, 1); /* its top face is a fan around (15, 15, 10) */
    add_pyramid(&m, apex, 2, 2);   /* standing on its tip, right there */
    CHECK(!is_solid(&ctx, &m, &r));
    CHECK(r.nonmanifold_vertices == 1);
    to_ctx(&ctx, &m);
    memset(&rr, 0, sizeof rr);
    rr.struct_size = sizeof rr;
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, &rr), SVAM_OK);
    CHECK(rr.sheets_separated == 1 && rr.edges_collapsed == 0);
    CHECK(float_exact(&m));
    CHECK_MSG(is_solid(&ctx, &m, &r), "after rounding: nmv %lu si %lu",
              (unsigned long)r.nonmanifold_vertices, (unsigned long)r.self_intersections);
    CHECK_NEAR(r.volume, 9000 + 32.0 / 3.0, 1e-4); /* the tip rises 4 ulps of 15 */
    for (i = 0; i < m.nv; i++)
        if (m.V[3 * i] == 15 && m.V[3 * i + 1] == 15) {
            on_face += m.V[3 * i + 2] == 10;   /* the face's fan centre stays */
            above += m.V[3 * i + 2] > 10 && m.V[3 * i + 2] < 10 + 1e-4; /* the tip lifts */
        }
    CHECK(on_face == 1 && above == 1);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(round_float32_two_tips_touching_are_pulled_apart)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    svam_mesh_report r;
    svam_round_report rr;
    const double apex[3] = {0.1, -0.3, 0.7}; /* not float-exact: rounded as well */
    test_ctx_init(&ctx, &ta);
    memset(&m, 0, sizeof m);
    add_pyramid(&m, apex, 1, 2);
    add_pyramid(&m, apex, 1, -2);
    CHECK(!is_solid(&ctx, &m, &r));
    to_ctx(&ctx, &m);
    memset(&rr, 0, sizeof rr);
    rr.struct_size = sizeof rr;
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, &rr), SVAM_OK);
    CHECK(rr.sheets_separated == 1);
    CHECK(float_exact(&m) && m.nv == 10);
    CHECK_MSG(is_solid(&ctx, &m, &r), "after rounding: nmv %lu si %lu",
              (unsigned long)r.nonmanifold_vertices, (unsigned long)r.self_intersections);
    CHECK(r.shells == 2);
    CHECK_NEAR(r.volume, 2 * 8.0 / 3.0, 1e-5);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(separate_touching_sheets_in_doubles_moves_only_the_tip_by_4_ulps)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, ref;
    svam_mesh_report r;
    svam_round_report rr;
    const double apex[3] = {15, 15, 10};
    size_t i, moved = 0;
    test_ctx_init(&ctx, &ta);
    prism(&m, 0, 0, 15, 0, 10, 1);
    add_pyramid(&m, apex, 2, 2);
    prism(&ref, 0, 0, 15, 0, 10, 1);
    add_pyramid(&ref, apex, 2, 2);
    to_ctx(&ctx, &m);
    memset(&rr, 0, sizeof rr);
    rr.struct_size = sizeof rr;
    CHECK_STATUS(svam_mesh_separate_touching_sheets(&ctx, &m, 1, &rr), SVAM_OK);
    CHECK(rr.sheets_separated == 1 && rr.edges_collapsed == 0);
    CHECK(is_solid(&ctx, &m, &r));
    CHECK(m.nt == ref.nt && m.nv == ref.nv);
    CHECK_NEAR(r.volume, 9000 + 32.0 / 3.0, 1e-9);
    for (i = 0; i < m.nv; i++) { /* every vertex is an input vertex but the lifted tip */
        const double *p = m.V + 3 * i;
        size_t j;
        int found = 0;
        for (j = 0; j < ref.nv && !found; j++)
            found = !memcmp(p, ref.V + 3 * j, 3 * sizeof(double));
        if (!found) {
            moved++;
            CHECK(p[0] == 15 && p[1] == 15 && p[2] == 10 + 4 * ldexp(1.0, 3 - 52));
        }
    }
    CHECK(moved == 1);
    free_plain(&ref);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* ---- sheets touching along edges -------------------------------------------------------
 * The exact Boolean keeps, where a solid touches itself along an edge, a vertex copy per
 * sheet (svam/csg.h): these meshes are built that way, every box or wedge with vertices of
 * its own. */

/* Append to m (malloc'd arrays) the box lo..hi with 8 vertices of its own; outward. */
static void add_box(svam_mesh *m, const double lo[3], const double hi[3])
{
    static const uint32_t faces[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                       2, 3, 7, 2, 7, 6, 1, 2, 6, 1, 6, 5, 3, 0, 4, 3, 4, 7};
    uint32_t v0 = (uint32_t)m->nv, i;
    m->V = (double *)realloc(m->V, 3 * (m->nv + 8) * sizeof(double));
    m->T = (uint32_t *)realloc(m->T, 3 * (m->nt + 12) * sizeof(uint32_t));
    for (i = 0; i < 8; i++) { /* 0-3 the bottom CCW from +z, 4-7 above them */
        m->V[3 * (v0 + i)] = (i & 3) == 1 || (i & 3) == 2 ? hi[0] : lo[0];
        m->V[3 * (v0 + i) + 1] = (i & 3) >= 2 ? hi[1] : lo[1];
        m->V[3 * (v0 + i) + 2] = i >= 4 ? hi[2] : lo[2];
    }
    for (i = 0; i < 36; i++)
        m->T[3 * m->nt + i] = v0 + faces[i];
    m->nv += 8;
    m->nt += 12;
}

/* Append the wedge (a triangular prism, z in [z0, z1]) over the xy triangle a, b, c
 * (counter-clockwise); vertices of its own; outward. */
static void add_wedge(svam_mesh *m, const double a[2], const double b[2], const double c[2],
                      double z0, double z1)
{
    static const uint32_t faces[24] = {0, 2, 1, 3, 4, 5, 0, 1, 4, 0, 4, 3,
                                       1, 2, 5, 1, 5, 4, 2, 0, 3, 2, 3, 5};
    const double *xy[3];
    uint32_t v0 = (uint32_t)m->nv, i;
    xy[0] = a, xy[1] = b, xy[2] = c;
    m->V = (double *)realloc(m->V, 3 * (m->nv + 6) * sizeof(double));
    m->T = (uint32_t *)realloc(m->T, 3 * (m->nt + 8) * sizeof(uint32_t));
    for (i = 0; i < 6; i++) {
        m->V[3 * (v0 + i)] = xy[i % 3][0];
        m->V[3 * (v0 + i) + 1] = xy[i % 3][1];
        m->V[3 * (v0 + i) + 2] = i < 3 ? z0 : z1;
    }
    for (i = 0; i < 24; i++)
        m->T[3 * m->nt + i] = v0 + faces[i];
    m->nv += 6;
    m->nt += 8;
}

/* Vertices of m that are no vertex of ref; each must lie strictly inside one of the
 * boxes lo[b]..hi[b] (the sheet retreated into its own solid), within `reach` of p0 or p1
 * (the ends of the contact edge). */
static size_t moved_inside(const svam_mesh *m, const svam_mesh *ref, const double (*lo)[3],
                           const double (*hi)[3], size_t nbox, const double *p0,
                           const double *p1, double reach, int *all_inside)
{
    size_t i, j, moved = 0;
    *all_inside = 1;
    for (i = 0; i < m->nv; i++) {
        const double *p = m->V + 3 * i;
        int found = 0, inside = 0;
        for (j = 0; j < ref->nv && !found; j++)
            found = !memcmp(p, ref->V + 3 * j, 3 * sizeof(double));
        if (found)
            continue;
        moved++;
        for (j = 0; j < nbox; j++)
            inside |= p[0] > lo[j][0] && p[0] < hi[j][0] && p[1] > lo[j][1] &&
                      p[1] < hi[j][1] && p[2] > lo[j][2] && p[2] < hi[j][2];
        if (!inside || (sqrt(dist2p(p, p0)) > reach && sqrt(dist2p(p, p1)) > reach))
            *all_inside = 0;
    }
    return moved;
}

TEST(round_float32_two_boxes_touching_along_an_edge_keep_their_own_vertices)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, ref;
    svam_mesh_report r;
    svam_round_report rr;
    const double lo[2][3] = {{10, 20, 30}, {11, 21, 30}}, hi[2][3] = {{11, 21, 31}, {12, 22, 31}};
    const double e0[3] = {11, 21, 30}, e1[3] = {11, 21, 31};
    const double ulp = ldexp(1.0, 4 - 23); /* of 31 */
    int inside;
    test_ctx_init(&ctx, &ta);
    memset(&m, 0, sizeof m);
    memset(&ref, 0, sizeof ref);
    add_box(&m, lo[0], hi[0]);
    add_box(&m, lo[1], hi[1]);
    add_box(&ref, lo[0], hi[0]);
    add_box(&ref, lo[1], hi[1]);
    CHECK(!is_solid(&ctx, &m, &r)); /* welded by position: the edge is used 4 times */
    CHECK(r.nonmanifold_edges == 1);
    to_ctx(&ctx, &m);
    svam_round_report_init(&rr);
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, &rr), SVAM_OK);
    CHECK(rr.edge_copies_moved == 2 && rr.edges_collapsed == 0);
    CHECK(float_exact(&m));
    CHECK(m.nv == 16 && m.nt == 24);
    CHECK_MSG(is_solid(&ctx, &m, &r), "after rounding: nme %lu nmv %lu si %lu",
              (unsigned long)r.nonmanifold_edges, (unsigned long)r.nonmanifold_vertices,
              (unsigned long)r.self_intersections);
    CHECK(r.shells == 2);
    CHECK_NEAR(r.volume, 2, 64 * ulp); /* at most a slab of 64 ulps under a unit face */
    /* the two ends of one box's copy of the edge moved, into that box, by a few ulps */
    CHECK(moved_inside(&m, &ref, lo, hi, 2, e0, e1, 64 * ulp, &inside) == 2 && inside);
    free_plain(&ref);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* Two solids as a checkerboard around one edge: material 1 the boxes A and C, material 2
 * the boxes B and D, each solid touching itself along the edge x = 1, y = 1; the faces
 * around it are shared. Both solids stay valid and no moved vertex enters the other. */
static void checker_boxes(double lo[4][3], double hi[4][3])
{
    int b, c;
    for (b = 0; b < 4; b++)
        for (c = 0; c < 3; c++) {
            int bit = c == 0 ? (b == 1 || b == 2) : c == 1 ? (b >= 2) : 0;
            lo[b][c] = c == 2 ? -0.5 : bit ? 1 : 0;
            hi[b][c] = c == 2 ? 0.5 : bit ? 2 : 1;
        }
}

static void checker_case(int to_float)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m[2], ref[2];
    svam_mesh_report r;
    svam_round_report rr;
    double lo[4][3], hi[4][3], mlo[2][3], mhi[2][3];
    const double e0[3] = {1, 1, -0.5}, e1[3] = {1, 1, 0.5};
    int k, c, inside;
    test_ctx_init(&ctx, &ta);
    checker_boxes(lo, hi); /* A = 0, B = 1, C = 2 (diagonal to A), D = 3 */
    memset(m, 0, sizeof m);
    memset(ref, 0, sizeof ref);
    for (k = 0; k < 2; k++) {
        add_box(&m[k], lo[k], hi[k]);          /* A | B */
        add_box(&m[k], lo[k + 2], hi[k + 2]);  /* C | D */
        add_box(&ref[k], lo[k], hi[k]);
        add_box(&ref[k], lo[k + 2], hi[k + 2]);
        CHECK(!is_solid(&ctx, &m[k], &r) && r.nonmanifold_edges == 1);
        to_ctx(&ctx, &m[k]);
    }
    svam_round_report_init(&rr);
    CHECK_STATUS(to_float ? svam_mesh_round_float32(&ctx, m, 2, &rr)
                          : svam_mesh_separate_touching_sheets(&ctx, m, 2, &rr), SVAM_OK);
    CHECK(rr.edge_copies_moved == 4 && rr.edges_collapsed == 0);
    for (k = 0; k < 2; k++) {
        CHECK_MSG(is_solid(&ctx, &m[k], &r), "mesh %d: nme %lu nmv %lu si %lu", k,
                  (unsigned long)r.nonmanifold_edges, (unsigned long)r.nonmanifold_vertices,
                  (unsigned long)r.self_intersections);
        CHECK_NEAR(r.volume, 2, 1e-5); /* moves of 64 float ulps at most */
        for (c = 0; c < 3; c++) {
            mlo[0][c] = lo[k][c], mhi[0][c] = hi[k][c];
            mlo[1][c] = lo[k + 2][c], mhi[1][c] = hi[k + 2][c];
        }
        /* strictly inside its own boxes: not in the other material's */
        CHECK(moved_inside(&m[k], &ref[k], (const double(*)[3])mlo, (const double(*)[3])mhi,
                           2, e0, e1, 1e-5, &inside) == 2 && inside);
        free_plain(&ref[k]);
        svam_mesh_free(&ctx, &m[k]);
    }
    CHECK_NO_LEAKS(&ta);
}

TEST(round_float32_checkerboard_of_two_solids_around_an_edge_separates_both)
{
    checker_case(1);
}

TEST(separate_touching_sheets_in_doubles_separates_an_edge_checkerboard)
{
    checker_case(0);
}

/* Two thin blades (wedges of angle 0.002) of one solid meeting edge on edge, as a layer
 * thinning out to the outline on both sides leaves them: their normals nearly cancel, so
 * the way in is along the blade. */
TEST(round_float32_blades_touching_edge_on_edge_are_pulled_apart)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    svam_mesh_report r;
    svam_round_report rr;
    const double tip[2] = {0.3, -0.2}, a0[2] = {-0.7, -0.199}, a1[2] = {-0.7, -0.201};
    const double b0[2] = {1.3, -0.201}, b1[2] = {1.3, -0.199};
    size_t i, moved = 0;
    test_ctx_init(&ctx, &ta);
    memset(&m, 0, sizeof m);
    add_wedge(&m, tip, a0, a1, 0, 1);
    add_wedge(&m, tip, b0, b1, 0, 1);
    CHECK(!is_solid(&ctx, &m, &r) && r.nonmanifold_edges == 1);
    to_ctx(&ctx, &m);
    svam_round_report_init(&rr);
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, &rr), SVAM_OK);
    CHECK(rr.edge_copies_moved == 2);
    CHECK(float_exact(&m));
    CHECK_MSG(is_solid(&ctx, &m, &r), "after rounding: nme %lu nmv %lu si %lu",
              (unsigned long)r.nonmanifold_edges, (unsigned long)r.nonmanifold_vertices,
              (unsigned long)r.self_intersections);
    CHECK(r.shells == 2);
    CHECK_NEAR(r.volume, 2 * 0.001, 2e-8); /* the rounding of the widths */
    for (i = 0; i < m.nv; i++) { /* the moved tip: off the other blade, along its own */
        const double *p = m.V + 3 * i;
        double dx = p[0] - (double)(float)tip[0], dy = p[1] - (double)(float)tip[1];
        if (dx * dx + dy * dy > 0 && dx * dx + dy * dy < 1e-10) {
            moved++;
            CHECK(fabs(dy) < 0.0011 * fabs(dx));
        }
    }
    CHECK(moved == 2);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(round_float32_survives_every_allocation_failure_leaving_the_mesh_untouched)
{
    double y0, y1, yp;
    long k;
    int reached_ok = 0;
    fold_ys(&y0, &y1, &yp);
    for (k = 1; k < 5000 && !reached_ok; k++) {
        svam_ctx ctx;
        test_alloc ta;
        svam_mesh m, ref;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        prism(&m, y0, y1, yp, 0, 10, 1);
        prism(&ref, y0, y1, yp, 0, 10, 1);
        to_ctx(&ctx, &m);
        ta.fail_at = ta.total_allocs + k;
        st = svam_mesh_round_float32(&ctx, &m, 1, NULL);
        ta.fail_at = 0;
        if (st == SVAM_OK) {
            reached_ok = 1;
            CHECK(m.nt == 12 || m.nt == 14); /* P collapsed or nudged */
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(m.nt == ref.nt && !memcmp(m.V, ref.V, 3 * ref.nv * sizeof *ref.V));
        }
        free_plain(&ref);
        svam_mesh_free(&ctx, &m);
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(reached_ok);
}

TEST(round_float32_refuses_bad_arguments)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    uint32_t T[3] = {0, 1, 7};
    double V[9] = {0};
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_mesh_round_float32(NULL, &m, 1, NULL), SVAM_E_INVALID_ARG);
    CHECK_STATUS(svam_mesh_round_float32(&ctx, NULL, 1, NULL), SVAM_E_INVALID_ARG);
    m.V = V, m.nv = 3, m.T = T, m.nt = 1; /* index 7 out of range */
    CHECK_STATUS(svam_mesh_round_float32(&ctx, &m, 1, NULL), SVAM_E_INVALID_ARG);
    CHECK(ctx.message[0] != 0);
    CHECK(m.V == V && m.T == T);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(round_float32_folded_needle_is_collapsed_and_the_solid_stays_valid),
    T(round_float32_shared_face_of_two_solids_stays_shared),
    T(round_float32_leaves_a_float_exact_solid_as_it_is),
    T(round_float32_survives_every_allocation_failure_leaving_the_mesh_untouched),
    T(round_float32_refuses_bad_arguments),
    T(round_float32_tip_touching_a_face_gets_a_vertex_of_its_own_off_the_face),
    T(round_float32_two_tips_touching_are_pulled_apart),
    T(separate_touching_sheets_in_doubles_moves_only_the_tip_by_4_ulps),
    T(round_float32_two_boxes_touching_along_an_edge_keep_their_own_vertices),
    T(round_float32_checkerboard_of_two_solids_around_an_edge_separates_both),
    T(separate_touching_sheets_in_doubles_separates_an_edge_checkerboard),
    T(round_float32_blades_touching_edge_on_edge_are_pulled_apart),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
