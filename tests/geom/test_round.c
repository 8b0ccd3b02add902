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
    CHECK(rr.edges_collapsed >= 1 && rr.passes >= 2);
    CHECK(float_exact(&m));
    CHECK_MSG(is_solid(&ctx, &m, &r), "after rounding: si %lu deg %lu nm %lu",
              (unsigned long)r.self_intersections, (unsigned long)r.degenerate_triangles,
              (unsigned long)r.nonmanifold_edges);
    CHECK(m.nt == 12 && m.nv == 8); /* P is gone: the top is two triangles */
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
    int k, shared = 0;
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
        for (b = 0; b < m[1].nt; b++)
            if (reversed_triangle(p, &m[1], b)) {
                shared++;
                break;
            }
    }
    CHECK_MSG(shared == 2, "%d shared triangles at z = 10, wanted 2", shared);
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
            CHECK(m.nt == 12);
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
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
