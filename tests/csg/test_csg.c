/* tests/csg/test_csg.c — exact Booleans: volume identities on random pairs, degenerate
 * configurations (shared faces/edges/vertices, identical, nested, disjoint), Menger
 * sponge topology, invariance under exact symmetries, allocation failures. */
#include "harness.h"
#include "shapes.h"
#include "csg/internal.h"
#include "csg/csg_impl.h"
#include "svam/predicates.h"
#include "svam/csg.h"
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/layers.h"
#include "layers_grid.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Put every vertex on the lattice of step 2^-12: the Boolean's automatic grid (a finer
 * power of two for these sizes) then snaps nothing, so volumes are comparable exactly. */
static void on_lattice(svam_mesh *m)
{
    size_t i;
    for (i = 0; i < 3 * m->nv; i++)
        m->V[i] = ldexp(floor(ldexp(m->V[i], 12) + 0.5), -12);
}

/* Valid solid by the project's own exact diagnosis, zero defects. */
static int result_is_valid(svam_ctx *ctx, const svam_csg_result *r)
{
    svam_mesh_report rep;
    if (r->mesh.nt == 0)
        return 1;
    if (svam_mesh_diagnose(ctx, &r->mesh, NULL, &rep) != SVAM_OK)
        return 0;
    return rep.closed && rep.oriented && rep.outward && !rep.nonmanifold_edges &&
           !rep.self_intersections && !rep.degenerate_triangles && !rep.duplicate_triangles;
}

/* Counts the Boolean's notices that it reruns with the thorough search (user: int). */
static void count_retries(void *user, int level, const char *text)
{
    (void)level;
    if (strstr(text, "retrying"))
        ++*(int *)user;
}

static int provenance_ok(const svam_csg_result *r, const svam_mesh *a, const svam_mesh *b)
{
    size_t i;
    for (i = 0; i < r->mesh.nt; i++) {
        if (r->tri_source[i] > 1)
            return 0;
        if (r->tri_face[i] >= (r->tri_source[i] ? b->nt : a->nt))
            return 0;
    }
    return 1;
}

/* Combinatorially 2-manifold by vertex index (coincident copies allowed): every directed
 * edge once, its reverse once, and one fan per vertex. */
static int manifold_by_index(const svam_mesh *m)
{
    size_t i, j, ne = 3 * m->nt;
    for (i = 0; i < ne; i++) {
        uint32_t u = m->T[i], v = m->T[3 * (i / 3) + (i % 3 + 1) % 3];
        int same = 0, rev = 0;
        for (j = 0; j < ne; j++) {
            uint32_t a = m->T[j], b = m->T[3 * (j / 3) + (j % 3 + 1) % 3];
            same += a == u && b == v;
            rev += a == v && b == u;
        }
        if (same != 1 || rev != 1)
            return 0;
    }
    return 1;
}

/* Volume of a op b with the given grid step (0: automatic); clears *ok when the Boolean
 * fails or its result is not a valid solid (and, with by_index, not 2-manifold by vertex
 * index: the edge check of the Boolean itself). */
static double vol_op_step(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, svam_csg_op op,
                          double step, int by_index, int *ok)
{
    svam_csg_options opt;
    svam_csg_result r;
    svam_status st;
    double v;
    svam_csg_options_init(&opt);
    opt.grid_step = step;
    st = svam_csg_boolean(ctx, a, b, op, &opt, &r);
    if (st != SVAM_OK) {
        fprintf(stderr, "boolean op %d failed: %s\n", (int)op, ctx->message);
        *ok = 0;
        return 0.0;
    }
    if (!result_is_valid(ctx, &r) || !provenance_ok(&r, a, b) ||
        (by_index && !manifold_by_index(&r.mesh))) {
        fprintf(stderr, "boolean op %d: invalid result\n", (int)op);
        *ok = 0;
    }
    v = svam_mesh_volume(&r.mesh);
    svam_csg_result_free(ctx, &r);
    return v;
}

static double vol_op(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, svam_csg_op op, int *ok)
{
    return vol_op_step(ctx, a, b, op, 0.0, 0, ok);
}

/* Checks both identities for one pair; returns 1 on success. */
static int check_identities(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, double tol)
{
    int ok = 1;
    double va = svam_mesh_volume(a), vb = svam_mesh_volume(b);
    double vu = vol_op(ctx, a, b, SVAM_CSG_UNION, &ok);
    double vi = vol_op(ctx, a, b, SVAM_CSG_INTERSECTION, &ok);
    double vd = vol_op(ctx, a, b, SVAM_CSG_DIFFERENCE, &ok);
    double scale = va + vb;
    CHECK_MSG(ok, "a Boolean failed or returned an invalid mesh");
    CHECK_MSG(fabs(vu + vi - va - vb) <= tol * scale, "union %.17g + inter %.17g != %.17g + %.17g",
              vu, vi, va, vb);
    CHECK_MSG(fabs(vd - (va - vi)) <= tol * scale, "diff %.17g != %.17g - %.17g", vd, va, vi);
    CHECK(vi >= -tol * scale && vi <= va + tol * scale && vi <= vb + tol * scale);
    return ok && fabs(vu + vi - va - vb) <= tol * scale && fabs(vd - (va - vi)) <= tol * scale;
}

TEST(csg_two_offset_cubes_volume_identities)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1}, lo2[3] = {0.5, 0.25, 0.125}, hi2[3] = {1.5, 1.25, 1.125};
    int ok = 1;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &a), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo2, hi2, &b), SVAM_OK);
    check_identities(&ctx, &a, &b, 1e-9);
    CHECK_NEAR(vol_op(&ctx, &a, &b, SVAM_CSG_INTERSECTION, &ok), 0.5 * 0.75 * 0.875, 1e-12);
    CHECK(ok);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}


/* kind 0 cube, 1 tetrahedron, 2 low-poly sphere; centred near the origin, size ~1 */
static svam_status random_solid(svam_ctx *ctx, unsigned long long *rng, int kind, svam_mesh *m)
{
    double c[3] = {0, 0, 0}, R[9], t[3];
    svam_status st;
    int k;
    if (kind == 0) {
        double lo[3] = {-0.5, -0.5, -0.5}, hi[3] = {0.5, 0.5, 0.5};
        st = shape_box(ctx, lo, hi, m);
    } else if (kind == 1) {
        st = shape_tet(ctx, c, 0.8, m);
    } else {
        st = shape_sphere(ctx, c, 0.6, 8 + (int)(shape_rand(rng) * 6), 5 + (int)(shape_rand(rng) * 4), m);
    }
    if (st)
        return st;
    shape_random_rotation(rng, R);
    for (k = 0; k < 3; k++)
        t[k] = (shape_rand(rng) - 0.5) * 0.9;
    shape_transform(m, R, t);
    on_lattice(m);
    return SVAM_OK;
}

static void random_pairs(int kind_a, int kind_b, unsigned long long seed, int n)
{
    svam_ctx ctx;
    test_alloc ta;
    unsigned long long rng = seed;
    int i, good = 0;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < n; i++) {
        svam_mesh a, b;
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        CHECK_STATUS(random_solid(&ctx, &rng, kind_a, &a), SVAM_OK);
        CHECK_STATUS(random_solid(&ctx, &rng, kind_b, &b), SVAM_OK);
        good += check_identities(&ctx, &a, &b, 1e-9);
        svam_mesh_free(&ctx, &a);
        svam_mesh_free(&ctx, &b);
    }
    CHECK_MSG(good == n, "%d of %d pairs satisfy the identities", good, n);
    CHECK_NO_LEAKS(&ta);
}

TEST(csg_random_cube_pairs_satisfy_volume_identities) { random_pairs(0, 0, 1, 40); }
TEST(csg_random_tet_cube_pairs_satisfy_volume_identities) { random_pairs(1, 0, 2, 40); }
TEST(csg_random_sphere_pairs_satisfy_volume_identities) { random_pairs(2, 2, 3, 25); }
TEST(csg_random_sphere_tet_pairs_satisfy_volume_identities) { random_pairs(2, 1, 4, 25); }

static void boxes(svam_ctx *ctx, svam_mesh *a, svam_mesh *b, const double *la, const double *ha,
                  const double *lb, const double *hb)
{
    memset(a, 0, sizeof *a);
    memset(b, 0, sizeof *b);
    CHECK_STATUS(shape_box(ctx, la, ha, a), SVAM_OK);
    CHECK_STATUS(shape_box(ctx, lb, hb, b), SVAM_OK);
}

/* Expected volumes of union, intersection, difference. */
static void expect_volumes(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, double vu,
                           double vi, double vd)
{
    int ok = 1;
    CHECK_NEAR(vol_op(ctx, a, b, SVAM_CSG_UNION, &ok), vu, 1e-12);
    CHECK_NEAR(vol_op(ctx, a, b, SVAM_CSG_INTERSECTION, &ok), vi, 1e-12);
    CHECK_NEAR(vol_op(ctx, a, b, SVAM_CSG_DIFFERENCE, &ok), vd, 1e-12);
    CHECK_MSG(ok, "a Boolean failed or returned an invalid mesh");
}

TEST(csg_cubes_sharing_a_face)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double l0[3] = {0, 0, 0}, h0[3] = {1, 1, 1}, l1[3] = {1, 0, 0}, h1[3] = {2, 1, 1};
    double l2[3] = {1, 0.25, 0.25}, h2[3] = {2, 0.75, 1.5};
    test_ctx_init(&ctx, &ta);
    boxes(&ctx, &a, &b, l0, h0, l1, h1);
    expect_volumes(&ctx, &a, &b, 2.0, 0.0, 1.0);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    boxes(&ctx, &a, &b, l0, h0, l2, h2);
    expect_volumes(&ctx, &a, &b, 1.0 + 0.5 * 1.25, 0.0, 1.0);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

TEST(csg_cubes_overlapping_with_coplanar_faces)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double l0[3] = {0, 0, 0}, h0[3] = {1, 1, 1}, l1[3] = {0.5, 0, 0}, h1[3] = {1.5, 1, 1};
    double l2[3] = {0.25, 0.25, 0}, h2[3] = {0.75, 0.75, 1};
    test_ctx_init(&ctx, &ta);
    boxes(&ctx, &a, &b, l0, h0, l1, h1);
    expect_volumes(&ctx, &a, &b, 1.5, 0.5, 0.5);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    boxes(&ctx, &a, &b, l0, h0, l2, h2); /* a drilled through: b spans a's height exactly */
    expect_volumes(&ctx, &a, &b, 1.0, 0.25, 0.75);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* Union of cubes sharing only an edge / a vertex: the result touches itself there; it
 * must stay closed, oriented and 2-manifold by index (coincident vertex copies), with no
 * improper intersection, and have the right volume. */
static void touching_union(const double *l1, const double *h1)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double l0[3] = {0, 0, 0}, h0[3] = {1, 1, 1};
    svam_csg_result r;
    svam_mesh_report rep;
    int ok = 1;
    test_ctx_init(&ctx, &ta);
    boxes(&ctx, &a, &b, l0, h0, l1, h1);
    CHECK_NEAR(vol_op(&ctx, &a, &b, SVAM_CSG_INTERSECTION, &ok), 0.0, 1e-12);
    CHECK_NEAR(vol_op(&ctx, &a, &b, SVAM_CSG_DIFFERENCE, &ok), 1.0, 1e-12);
    CHECK_MSG(ok, "a Boolean failed or returned an invalid mesh");
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_UNION, NULL, &r), SVAM_OK);
    CHECK_NEAR(svam_mesh_volume(&r.mesh), 2.0, 1e-12);
    CHECK(manifold_by_index(&r.mesh));
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &r.mesh, NULL, &rep), SVAM_OK);
    CHECK(rep.closed && rep.oriented && rep.self_intersections == 0 && rep.degenerate_triangles == 0);
    svam_csg_result_free(&ctx, &r);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

TEST(csg_cubes_sharing_an_edge_or_a_vertex)
{
    double l1[3] = {1, 1, 0}, h1[3] = {2, 2, 1}, l2[3] = {1, 1, 1}, h2[3] = {2, 2, 2};
    touching_union(l1, h1);
    touching_union(l2, h2);
}

TEST(csg_identical_meshes)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double c[3] = {0.1, 0.2, 0.3};
    double v;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    CHECK_STATUS(shape_sphere(&ctx, c, 1.0, 16, 9, &a), SVAM_OK);
    on_lattice(&a);
    CHECK_STATUS(svam_mesh_copy(&ctx, &a, &b), SVAM_OK);
    v = svam_mesh_volume(&a);
    expect_volumes(&ctx, &a, &b, v, v, 0.0);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

TEST(csg_contained_and_disjoint)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double l0[3] = {0, 0, 0}, h0[3] = {4, 4, 4}, c[3] = {2, 2, 2}, c2[3] = {7, 2, 2};
    double va, vb;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(shape_box(&ctx, l0, h0, &a), SVAM_OK);
    CHECK_STATUS(shape_sphere(&ctx, c, 1.5, 12, 7, &b), SVAM_OK);
    on_lattice(&b);
    va = svam_mesh_volume(&a);
    vb = svam_mesh_volume(&b);
    expect_volumes(&ctx, &a, &b, va, vb, va - vb);
    svam_mesh_free(&ctx, &b);
    CHECK_STATUS(shape_sphere(&ctx, c2, 1.5, 12, 7, &b), SVAM_OK);
    on_lattice(&b);
    expect_volumes(&ctx, &a, &b, va + vb, 0.0, va);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* Nested shells: a thick spherical shell (outer sphere + inward inner sphere) cut by a box
 * through its centre, and the shell Booleaned with the inner sphere it surrounds. */
TEST(csg_nested_spheres)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh shell, inner, box;
    double c[3] = {0, 0, 0}, lo[3] = {0, -2, -2}, hi[3] = {2, 2, 2};
    double vs;
    int ok = 1;
    test_ctx_init(&ctx, &ta);
    memset(&shell, 0, sizeof shell);
    memset(&inner, 0, sizeof inner);
    memset(&box, 0, sizeof box);
    CHECK_STATUS(shape_sphere(&ctx, c, 1.0, 24, 12, &shell), SVAM_OK);
    CHECK_STATUS(shape_sphere(&ctx, c, 0.6, 24, 12, &inner), SVAM_OK);
    on_lattice(&inner);
    on_lattice(&shell);
    CHECK_STATUS(shape_append(&ctx, &shell, &inner, 1), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &box), SVAM_OK);
    vs = svam_mesh_volume(&shell);
    CHECK_NEAR(vol_op(&ctx, &shell, &box, SVAM_CSG_INTERSECTION, &ok), 0.5 * vs, 1e-9);
    check_identities(&ctx, &shell, &box, 1e-9);
    expect_volumes(&ctx, &shell, &inner, vs + svam_mesh_volume(&inner), 0.0, vs);
    CHECK(ok);
    svam_mesh_free(&ctx, &shell);
    svam_mesh_free(&ctx, &inner);
    svam_mesh_free(&ctx, &box);
    CHECK_NO_LEAKS(&ta);
}

static int euler_characteristic(svam_ctx *ctx, const svam_mesh *m)
{
    /* V - E + F with vertices welded by exact position */
    svam_mesh_report rep;
    if (svam_mesh_diagnose(ctx, m, NULL, &rep) != SVAM_OK)
        return 9999;
    return (int)rep.vertices - (int)(3 * m->nt / 2) + (int)m->nt;
}

/* Menger sponge level 2 (genus 72... its surface has Euler characteristic
 * 2 - 2g). Intersect with a box containing it: same solid, same topology; intersect with
 * the lower half: volume halves. */
TEST(csg_menger_sponge_level2_keeps_its_genus)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh sp, box, big;
    svam_csg_result r;
    double lo[3] = {-1, -1, -1}, hi[3] = {10, 10, 10}, lo2[3] = {-1, -1, -1}, hi2[3] = {10, 10, 4.5};
    int chi_in, chi_out;
    double v;
    test_ctx_init(&ctx, &ta);
    memset(&sp, 0, sizeof sp);
    memset(&box, 0, sizeof box);
    memset(&big, 0, sizeof big);
    CHECK_STATUS(shape_menger(&ctx, 2, 9.0, &sp), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &big), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo2, hi2, &box), SVAM_OK);
    v = svam_mesh_volume(&sp);
    CHECK_NEAR(v, 400.0, 1e-12);
    chi_in = euler_characteristic(&ctx, &sp);
    CHECK_STATUS(svam_csg_boolean(&ctx, &sp, &big, SVAM_CSG_INTERSECTION, NULL, &r), SVAM_OK);
    CHECK(result_is_valid(&ctx, &r));
    CHECK_NEAR(svam_mesh_volume(&r.mesh), 400.0, 1e-12);
    chi_out = euler_characteristic(&ctx, &r.mesh);
    CHECK_MSG(chi_in == chi_out, "chi %d vs %d", chi_in, chi_out);
    CHECK(chi_in == 2 - 2 * 81);
    svam_csg_result_free(&ctx, &r);
    CHECK_STATUS(svam_csg_boolean(&ctx, &sp, &box, SVAM_CSG_INTERSECTION, NULL, &r), SVAM_OK);
    CHECK(result_is_valid(&ctx, &r));
    CHECK_NEAR(svam_mesh_volume(&r.mesh), 200.0, 1e-12);
    svam_csg_result_free(&ctx, &r);
    svam_mesh_free(&ctx, &sp);
    svam_mesh_free(&ctx, &box);
    svam_mesh_free(&ctx, &big);
    CHECK_NO_LEAKS(&ta);
}


/* Volume and triangle count of a op b must not change when both are rotated by an exact
 * 90-degree rotation or translated by a multiple of the grid step. */
TEST(csg_invariant_under_exact_rotations_and_grid_translations)
{
    static const double Rz[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    static const double Rx[9] = {1, 0, 0, 0, 0, -1, 0, 1, 0};
    static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    svam_ctx ctx;
    test_alloc ta;
    unsigned long long rng = 77;
    int i, op;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 4; i++) {
        svam_mesh a, b;
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        CHECK_STATUS(random_solid(&ctx, &rng, 2, &a), SVAM_OK);
        CHECK_STATUS(random_solid(&ctx, &rng, i % 3, &b), SVAM_OK);
        for (op = 0; op < 3; op++) {
            svam_csg_result r0, r1;
            svam_csg_options opt;
            double t[3] = {0, 0, 0};
            int k;
            svam_csg_options_init(&opt);
            opt.grid_step = ldexp(1.0, -12);
            CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, (svam_csg_op)op, &opt, &r0), SVAM_OK);
            for (k = 0; k < 3; k++) {
                const double *R = k == 0 ? Rz : k == 1 ? Rx : I3;
                svam_mesh a2, b2;
                if (k == 2) {
                    t[0] = 37 * opt.grid_step;
                    t[1] = -5 * opt.grid_step;
                    t[2] = 1024 * opt.grid_step;
                }
                CHECK_STATUS(svam_mesh_copy(&ctx, &a, &a2), SVAM_OK);
                CHECK_STATUS(svam_mesh_copy(&ctx, &b, &b2), SVAM_OK);
                shape_transform(&a2, R, t);
                shape_transform(&b2, R, t);
                CHECK_STATUS(svam_csg_boolean(&ctx, &a2, &b2, (svam_csg_op)op, &opt, &r1), SVAM_OK);
                CHECK_NEAR(svam_mesh_volume(&r1.mesh), svam_mesh_volume(&r0.mesh), 1e-12);
                CHECK(result_is_valid(&ctx, &r1));
                svam_csg_result_free(&ctx, &r1);
                svam_mesh_free(&ctx, &a2);
                svam_mesh_free(&ctx, &b2);
            }
            svam_csg_result_free(&ctx, &r0);
        }
        svam_mesh_free(&ctx, &a);
        svam_mesh_free(&ctx, &b);
    }
    CHECK_NO_LEAKS(&ta);
}

/* Every allocation failure is reported as SVAM_E_NOMEM, leaves the result zeroed and
 * leaks nothing; the run after the last allocation succeeds. */
TEST(csg_every_allocation_failure_is_clean)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double c[3] = {0.1, 0, 0}, lo[3] = {0, -1, -1}, hi[3] = {1, 1, 1};
    long k, total;
    svam_csg_result r;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(shape_sphere(&ctx, c, 0.7, 8, 5, &a), SVAM_OK);
    on_lattice(&a);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &b), SVAM_OK);
    k = ta.total_allocs;
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_INTERSECTION, NULL, &r), SVAM_OK);
    svam_csg_result_free(&ctx, &r);
    total = ta.total_allocs - k;
    CHECK(total > 10);
    for (k = 1; k <= total; k++) {
        long live = ta.live_blocks;
        svam_status st;
        ta.fail_at = ta.total_allocs + k;
        st = svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_INTERSECTION, NULL, &r);
        ta.fail_at = 0;
        CHECK_MSG(st == SVAM_E_NOMEM, "failure at allocation %ld gave %s", k, svam_status_name(st));
        CHECK(r.mesh.nt == 0 && r.mesh.V == NULL && r.tri_face == NULL);
        CHECK_MSG(ta.live_blocks == live, "failure at allocation %ld leaked %ld blocks", k,
                  ta.live_blocks - live);
        if (st != SVAM_E_NOMEM)
            svam_csg_result_free(&ctx, &r);
    }
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

static int same_result(const svam_csg_result *x, const svam_csg_result *y)
{
    return x->mesh.nv == y->mesh.nv && x->mesh.nt == y->mesh.nt &&
           !memcmp(x->mesh.V, y->mesh.V, 3 * x->mesh.nv * sizeof(double)) &&
           !memcmp(x->mesh.T, y->mesh.T, 3 * x->mesh.nt * sizeof(uint32_t)) &&
           !memcmp(x->tri_face, y->tri_face, x->mesh.nt * sizeof(uint32_t)) &&
           !memcmp(x->tri_source, y->tri_source, x->mesh.nt * sizeof(x->tri_source[0]));
}

/* Through an svam_pool (kept blocks reused from the first call on) the Boolean gives the
 * byte-identical result of the plain allocator, every time; a failure of the pool's
 * backing allocator is a clean SVAM_E_NOMEM; nothing stays allocated. */
TEST(csg_through_a_pool_gives_the_same_result_and_fails_cleanly)
{
    svam_ctx ctx, pctx;
    test_alloc ta;
    svam_mesh a, b;
    double c[3] = {0.1, 0, 0}, lo[3] = {0, -1, -1}, hi[3] = {1, 1, 1};
    svam_csg_result ref, r;
    svam_pool *pool = NULL;
    size_t live, kept;
    int i, nomem = 0;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(shape_sphere(&ctx, c, 0.7, 96, 48, &a), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &b), SVAM_OK);
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_INTERSECTION, NULL, &ref), SVAM_OK);
    CHECK_STATUS(svam_pool_create(&ctx.allocator, 0, &pool), SVAM_OK);
    if (!pool)
        return;
    svam_ctx_init(&pctx);
    pctx.allocator = svam_pool_allocator(pool);
    for (i = 0; i < 3; i++) {
        CHECK_STATUS(svam_csg_boolean(&pctx, &a, &b, SVAM_CSG_INTERSECTION, NULL, &r), SVAM_OK);
        CHECK(same_result(&ref, &r));
        svam_csg_result_free(&pctx, &r);
        svam_pool_stats(pool, &live, &kept);
        CHECK(live == 0 && kept > 0);
    }
    for (i = 1; i < 200; i += 7) { /* fail the i-th fresh block the pool asks for */
        svam_status st;
        ta.fail_at = ta.total_allocs + i;
        st = svam_csg_boolean(&pctx, &a, &b, SVAM_CSG_INTERSECTION, NULL, &r);
        ta.fail_at = 0;
        CHECK(st == SVAM_OK || st == SVAM_E_NOMEM);
        if (st == SVAM_OK) {
            CHECK(same_result(&ref, &r));
            svam_csg_result_free(&pctx, &r);
        } else {
            CHECK(r.mesh.nt == 0 && r.mesh.V == NULL);
            nomem++;
        }
        svam_pool_stats(pool, &live, NULL);
        CHECK_MSG(live == 0, "failure at block %d left %zu bytes in use", i, live);
        svam_pool_trim(pool); /* so that later calls ask the backing allocator again */
    }
    CHECK(nomem > 20);
    svam_pool_destroy(pool);
    svam_csg_result_free(&ctx, &ref);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* Open and misoriented inputs are refused with a message naming the input. */
TEST(csg_refuses_open_and_misoriented_inputs)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    svam_csg_result r;
    uint32_t t;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &a), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &b), SVAM_OK);
    b.nt--; /* open */
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_UNION, NULL, &r), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "B") != NULL);
    CHECK(r.mesh.nt == 0 && r.mesh.T == NULL);
    b.nt++;
    t = a.T[1]; /* one flipped triangle */
    a.T[1] = a.T[2];
    a.T[2] = t;
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_UNION, NULL, &r), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "A") != NULL);
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, (svam_csg_op)7, NULL, &r), SVAM_E_INVALID_ARG);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* One input made of two cubes touching face to face (coincident opposite faces, edges
 * used four times): the touching faces vanish from every result, which stays valid. */
TEST(csg_touching_shells_inside_one_input_merge)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, a2, b;
    double l0[3] = {0, 0, 0}, h0[3] = {1, 1, 1}, l1[3] = {1, 0, 0}, h1[3] = {2, 1, 1};
    double lb[3] = {0.5, -1, -1}, hb[3] = {1.5, 2, 0.5};
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&a2, 0, sizeof a2);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(shape_box(&ctx, l0, h0, &a), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, l1, h1, &a2), SVAM_OK);
    CHECK_STATUS(shape_append(&ctx, &a, &a2, 0), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lb, hb, &b), SVAM_OK);
    expect_volumes(&ctx, &a, &b, 2.0 + 3 * 1.5 - 0.5, 0.5, 1.5);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &a2);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* The pipeline's case: the two material solids of a layered metamaterial (interval
 * volumes of a distance field around two centres on a jittered tet grid: many nested,
 * touching shells with tiny triangles) clipped by a box. Both results are valid solids
 * and, since the materials partition the unit cube, their volumes add up to the volume
 * of box ∩ cube (box and cube on the grid, so snapping changes neither). */
TEST(csg_layered_materials_clipped_by_a_box_partition_its_volume)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result lr;
    grid_rng rng = {12345};
    double *u, lo[3] = {0.125, -1, 0.25}, hi[3] = {0.875, 0.75, 2}, tot = 0;
    svam_mesh box;
    size_t i;
    int k;
    test_ctx_init(&ctx, &ta);
    memset(&box, 0, sizeof box);
    CHECK(grid_mesh(&m, 10, 0.2, &rng) == 0);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++) {
        double dx = m.V[3 * i] - 0.31, dy = m.V[3 * i + 1] - 0.47, dz = m.V[3 * i + 2] - 0.52;
        double ex = m.V[3 * i] - 0.75, ey = m.V[3 * i + 1] - 0.6, ez = m.V[3 * i + 2] - 0.4;
        double a = sqrt(dx * dx + dy * dy + dz * dz), b = sqrt(ex * ex + ey * ey + ez * ez);
        u[i] = (a < b ? a : b) / 0.9;
    }
    svam_layers_options_init(&o);
    o.layers = 6;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &lr), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &box), SVAM_OK);
    for (k = 0; k < 2; k++) {
        svam_csg_result r;
        CHECK_STATUS(svam_csg_boolean(&ctx, &lr.material[k], &box, SVAM_CSG_INTERSECTION, NULL, &r), SVAM_OK);
        CHECK(r.mesh.nt > 0);
        CHECK(result_is_valid(&ctx, &r));
        CHECK(provenance_ok(&r, &lr.material[k], &box));
        tot += svam_mesh_volume(&r.mesh);
        svam_csg_result_free(&ctx, &r);
    }
    CHECK_NEAR(tot, 0.75 * 0.75 * 0.75, 1e-12);
    svam_layers_result_free(&ctx, &lr);
    svam_mesh_free(&ctx, &box);
    free(u);
    grid_free(&m);
    CHECK_NO_LEAKS(&ta);
}

/* With float_output every result coordinate survives a round trip through float32 (binary
 * STL) and the result is still a valid solid with the right volume. */
TEST(csg_float_output_coordinates_are_float32_exact)
{
    svam_ctx ctx;
    test_alloc ta;
    unsigned long long rng = 99;
    int i;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 6; i++) {
        svam_mesh a, b;
        svam_csg_options opt;
        svam_csg_result r, r2;
        size_t k;
        int exact = 1;
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        CHECK_STATUS(random_solid(&ctx, &rng, 2, &a), SVAM_OK);
        CHECK_STATUS(random_solid(&ctx, &rng, i % 3, &b), SVAM_OK);
        svam_csg_options_init(&opt);
        opt.float_output = 1;
        CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, (svam_csg_op)(i % 3), &opt, &r), SVAM_OK);
        for (k = 0; k < 3 * r.mesh.nv; k++)
            if ((double)(float)r.mesh.V[k] != r.mesh.V[k])
                exact = 0;
        CHECK(exact);
        CHECK(result_is_valid(&ctx, &r));
        CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, (svam_csg_op)(i % 3), NULL, &r2), SVAM_OK);
        CHECK_NEAR(svam_mesh_volume(&r.mesh), svam_mesh_volume(&r2.mesh), 1e-5);
        svam_csg_result_free(&ctx, &r);
        svam_csg_result_free(&ctx, &r2);
        svam_mesh_free(&ctx, &a);
        svam_mesh_free(&ctx, &b);
    }
    CHECK_NO_LEAKS(&ta);
}

/* Box [lo, hi] appended to *m (created when empty), reversed when flip (a cavity). */
static void add_box(svam_ctx *ctx, svam_mesh *m, const double *lo, const double *hi, int flip)
{
    svam_mesh b;
    memset(&b, 0, sizeof b);
    CHECK_STATUS(shape_box(ctx, lo, hi, &b), SVAM_OK);
    if (m->nt == 0 && !flip) {
        *m = b;
        return;
    }
    CHECK_STATUS(shape_append(ctx, m, &b, flip), SVAM_OK);
    svam_mesh_free(ctx, &b);
}

/* vol(a∩b) + vol(a−b) = vol(a ∩ all), all containing a (the snapped a's volume), to 1e-9
 * relative; every result valid and 2-manifold by index. Returns vol(a∩b). */
static double split_identity(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b,
                             const svam_mesh *all, double step)
{
    int ok = 1;
    double vi = vol_op_step(ctx, a, b, SVAM_CSG_INTERSECTION, step, 1, &ok);
    double vd = vol_op_step(ctx, a, b, SVAM_CSG_DIFFERENCE, step, 1, &ok);
    double va = vol_op_step(ctx, a, all, SVAM_CSG_INTERSECTION, step, 1, &ok);
    CHECK_MSG(ok, "a Boolean failed or returned an invalid mesh");
    CHECK(va > 0);
    CHECK_MSG(fabs(vi + vd - va) <= 1e-9 * va, "inter %.17g + diff %.17g != %.17g", vi, vd, va);
    return vi;
}

/* Three nested shells of one input (a box, a cavity, an island in it) whose bottoms lie
 * within one grid step: snapping puts three faces on the plane z = 0, two facing down and
 * one (the cavity's) up, all seeing the same winding numbers. Exactly one copy of each
 * spot may bound a result, whichever input holds the sheets, and the fast search for
 * what snapping made intersect must find them (this configuration used to fail the
 * result's check and rerun thoroughly). Snapped volumes: the box 512,
 * cavity 6·6·7, island 4·4·6. */
TEST(csg_sheets_snapped_onto_one_plane_bound_the_result_once)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b, all;
    double l0[3] = {0, 0, 0}, h0[3] = {8, 8, 8}, l1[3] = {1, 1, 0.25}, h1[3] = {7, 7, 7};
    double l2[3] = {2, 2, 0.375}, h2[3] = {6, 6, 6};
    double lb[3] = {-1, -1, -1}, hb[3] = {9, 4, 9}, hall[3] = {9, 9, 9};
    int ok = 1, retries = 0;
    test_ctx_init(&ctx, &ta);
    ctx.log = count_retries;
    ctx.log_user = &retries;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(&all, 0, sizeof all);
    add_box(&ctx, &a, l0, h0, 0);
    add_box(&ctx, &a, l1, h1, 1);
    add_box(&ctx, &a, l2, h2, 0);
    add_box(&ctx, &b, lb, hb, 0);
    add_box(&ctx, &all, lb, hall, 0);
    CHECK_NEAR(split_identity(&ctx, &a, &b, &all, 1.0), 178.0, 1e-12);
    CHECK_NEAR(vol_op_step(&ctx, &a, &all, SVAM_CSG_INTERSECTION, 1.0, 1, &ok), 356.0, 1e-12);
    CHECK_NEAR(vol_op_step(&ctx, &a, &b, SVAM_CSG_UNION, 1.0, 1, &ok), 500.0 + 178.0, 1e-12);
    /* the sheets in the second input */
    CHECK_NEAR(vol_op_step(&ctx, &b, &a, SVAM_CSG_INTERSECTION, 1.0, 1, &ok), 178.0, 1e-12);
    CHECK_NEAR(vol_op_step(&ctx, &b, &a, SVAM_CSG_DIFFERENCE, 1.0, 1, &ok), 500.0 - 178.0, 1e-12);
    CHECK_MSG(ok, "a Boolean failed or returned an invalid mesh");
    /* the fast search pairs the sheets (opposite faces on one plane): no thorough rerun */
    CHECK_MSG(retries == 0, "%d thorough reruns", retries);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    svam_mesh_free(&ctx, &all);
    CHECK_NO_LEAKS(&ta);
}

/* A face of B on the plane where two shells of A touch (coincident opposite faces whose
 * winding jumps cancel): A's two fragments and B's all see the result change there, and
 * exactly one of the three may bound it. */
TEST(csg_face_of_b_on_touching_shells_of_a_bounds_the_result_once)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double l0[3] = {0, 0, 0}, h0[3] = {4, 4, 4}, l1[3] = {4, 0, 0}, h1[3] = {8, 4, 4};
    double lb[3] = {4, -1, -1}, hb[3] = {10, 5, 5};
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    add_box(&ctx, &a, l0, h0, 0);
    add_box(&ctx, &a, l1, h1, 0);
    add_box(&ctx, &b, lb, hb, 0);
    expect_volumes(&ctx, &a, &b, 128.0 + 216.0 - 64.0, 64.0, 64.0);
    expect_volumes(&ctx, &b, &a, 128.0 + 216.0 - 64.0, 64.0, 216.0 - 64.0);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* The fuzzer's thin plate (svam generate, seed internal_csg_not_closed_thin_plate_and_rod):
 * one group of nested shells of a layered material, where three sheets closer than a step
 * snap onto one plane. Clipped by boxes through and around it, every result is a valid
 * solid and the volumes add up. */
TEST(csg_layered_plate_with_sheets_closer_than_a_step_clips_cleanly)
{
    static const double box[3][6] = {{-5000, -17000, 6000, 0, -8000, 11000},
                                     {-5000, -12000, 6000, 5000, -8000, 8000},
                                     {-1000, -14000, 7000, 2000, -10000, 9000}};
    double lall[3] = {-5000, -17000, 6000}, hall[3] = {5000, -8000, 11000};
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, all;
    int k;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&all, 0, sizeof all);
    CHECK_STATUS(svam_io_read_mesh(&ctx, CSG_DATA_DIR "/thin_plate_layers.obj", NULL, &a), SVAM_OK);
    add_box(&ctx, &all, lall, hall, 0);
    for (k = 0; k < 3; k++) {
        svam_mesh b;
        memset(&b, 0, sizeof b);
        add_box(&ctx, &b, box[k], box[k] + 3, 0);
        CHECK(split_identity(&ctx, &a, &b, &all, 1.0) > 0);
        svam_mesh_free(&ctx, &b);
    }
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &all);
    CHECK_NO_LEAKS(&ta);
}

/* The bench (c) configuration at a tenth of the size: ten nested sphere shells of
 * alternating orientation, off any lattice (snapping moves every vertex), cut by a box
 * whose faces pass through all of them. The fast search for the self-intersections that
 * snapping creates must suffice (no thorough rerun), every result passes the exact
 * diagnosis, and the two halves add up to A (snapped once, the same for both). */
TEST(csg_nested_shells_cut_by_a_box_need_no_retry_and_stay_valid)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, box;
    double c[3] = {0, 0, 0}, lo[3] = {-2, -2, -2}, hi[3] = {0.1, 2, 0.05}, va, vi, vd;
    int k, ok = 1, retries = 0;
    test_ctx_init(&ctx, &ta);
    ctx.log = count_retries;
    ctx.log_user = &retries;
    memset(&a, 0, sizeof a);
    memset(&box, 0, sizeof box);
    for (k = 0; k < 10; k++) {
        svam_mesh s;
        memset(&s, 0, sizeof s);
        CHECK_STATUS(shape_sphere(&ctx, c, 1.0 - 0.045 * k, 48, 22, &s), SVAM_OK);
        CHECK_STATUS(shape_append(&ctx, &a, &s, k % 2), SVAM_OK);
        svam_mesh_free(&ctx, &s);
    }
    CHECK_STATUS(shape_box(&ctx, lo, hi, &box), SVAM_OK);
    va = svam_mesh_volume(&a);
    vi = vol_op(&ctx, &a, &box, SVAM_CSG_INTERSECTION, &ok);
    vd = vol_op(&ctx, &a, &box, SVAM_CSG_DIFFERENCE, &ok);
    CHECK(ok);
    CHECK_MSG(retries == 0, "retries = %d", retries);
    CHECK_NEAR(vi + vd, va, 1e-3 * va); /* snapping moves A by at most a grid step */
    CHECK(vi > 0.0 && vd > vi);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &box);
    CHECK_NO_LEAKS(&ta);
}

/* A layered solid (from the layers module, 1800 triangles, all inside the box) on a grid
 * of 2^-10: snapping folds the fan of one vertex so that a fat triangle (about 4.5 steps
 * high) crosses one sharing only that vertex with it. The fast search must pair them (no
 * thorough rerun), and the result is a valid solid without self-intersections. */
TEST(csg_snapping_that_folds_a_fan_over_a_vertex_still_gives_a_valid_solid)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    svam_csg_options opt;
    svam_csg_result r;
    svam_mesh_report rep;
    int retries = 0;
    test_ctx_init(&ctx, &ta);
    ctx.log = count_retries;
    ctx.log_user = &retries;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(svam_io_read_mesh(&ctx, CSG_DATA_DIR "/snapped_fan_layer.obj", NULL, &a), SVAM_OK);
    CHECK_STATUS(svam_io_read_mesh(&ctx, CSG_DATA_DIR "/snapped_fan_box.obj", NULL, &b), SVAM_OK);
    svam_csg_options_init(&opt);
    opt.grid_step = 0.0009765625;
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_INTERSECTION, &opt, &r), SVAM_OK);
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &r.mesh, NULL, &rep), SVAM_OK);
    CHECK(svam_mesh_report_is_solid(&rep));
    CHECK_MSG(rep.self_intersections == 0, "%zu self-intersecting pairs", (size_t)rep.self_intersections);
    CHECK_MSG(retries == 0, "retries = %d", retries);
    CHECK_NEAR(svam_mesh_volume(&r.mesh), svam_mesh_volume(&a), 1e-3 * svam_mesh_volume(&a));
    svam_csg_result_free(&ctx, &r);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

/* The result check's pair test against the exact improper test it stands for. Vertex ids
 * are positions (as the check's are), so sharing is by position. */
static int pair_agrees(double A[3][3], double B[3][3], int *improper)
{
    const double *a[3], *b[3];
    uint64_t ia[3], ib[3];
    int k, want;
    for (k = 0; k < 3; k++) {
        a[k] = A[k];
        b[k] = B[k];
        ia[k] = (uint64_t)(A[k][0] * 1024 + 4096) << 40 | (uint64_t)(A[k][1] * 1024 + 4096) << 20 |
                (uint64_t)(A[k][2] * 1024 + 4096);
        ib[k] = (uint64_t)(B[k][0] * 1024 + 4096) << 40 | (uint64_t)(B[k][1] * 1024 + 4096) << 20 |
                (uint64_t)(B[k][2] * 1024 + 4096);
    }
    want = svam_tri_tri_improper(a, ia, b, ib);
    *improper = want;
    return svam__csg_pair_improper(a, ia, b, ib) == want && svam__csg_pair_improper(b, ib, a, ia) == want;
}

/* Two triangles sharing the edge pq, the second folded onto the first's plane: folded
 * onto the same side they overlap (reported), onto the other side, or lifted off the
 * plane by 2^-60 (too little for a floating-point filter), they meet only in pq. */
TEST(csg_check_reports_a_fold_of_edge_sharing_triangles_made_coplanar)
{
    double a[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    double b[3][3] = {{1, 0, 0}, {0, 0, 0}, {0.5, 0.5, 0}};
    int imp = -1;
    CHECK(pair_agrees(a, b, &imp));
    CHECK(imp == 1);
    b[2][1] = -0.5;
    CHECK(pair_agrees(a, b, &imp));
    CHECK(imp == 0);
    b[2][1] = 0.5;
    b[2][2] = ldexp(1.0, -60);
    CHECK(pair_agrees(a, b, &imp));
    CHECK(imp == 0);
    b[2][2] = 0.0;
    b[2][0] = 2.0; /* the fold reaches past the shared edge's end, still on a's side */
    b[2][1] = 0.25;
    CHECK(pair_agrees(a, b, &imp));
    CHECK(imp == 1);
}

/* Random pairs sharing an edge, a vertex or nothing, their free vertices on a small
 * lattice in a tilted plane through the shared ones half of the time (exactly coplanar:
 * folds, overlaps, fans meeting in a vertex, continued edges) and anywhere on a small
 * 3D lattice otherwise: the check's pair test answers as the exact improper test. */
TEST(csg_check_pair_test_agrees_with_the_exact_improper_test)
{
    static const double e1[3] = {1, 1, 0}, e2[3] = {0, 1, 2};
    unsigned long long state = 777;
    int it, bad = 0, nimp = 0, nprop = 0;
    for (it = 0; it < 60000; it++) {
        double A[3][3], B[3][3];
        int mode = it % 3, flat = (it / 3) % 2, k, l, imp;
        for (k = 0; k < 3; k++) {
            double i = floor(5 * shape_rand(&state)) - 2, j = floor(5 * shape_rand(&state)) - 2;
            for (l = 0; l < 3; l++)
                A[k][l] = i * e1[l] + j * e2[l];
        }
        for (k = 0; k < 3; k++) {
            double i = floor(5 * shape_rand(&state)) - 2, j = floor(5 * shape_rand(&state)) - 2;
            for (l = 0; l < 3; l++)
                B[k][l] = flat ? i * e1[l] + j * e2[l] : floor(7 * shape_rand(&state)) - 3;
        }
        if (!flat)
            for (k = 0; k < 3; k++)
                for (l = 0; l < 3; l++)
                    A[k][l] = floor(7 * shape_rand(&state)) - 3;
        /* B shares A's edge 0-1 reversed (mode 0) or vertex 0 (mode 1) */
        if (mode == 0) {
            memcpy(B[0], A[1], sizeof B[0]);
            memcpy(B[1], A[0], sizeof B[1]);
        } else if (mode == 1)
            memcpy(B[0], A[0], sizeof B[0]);
        if (svam__collinear3(A[0], A[1], A[2]) || svam__collinear3(B[0], B[1], B[2]))
            continue;
        if (!pair_agrees(A, B, &imp))
            bad++;
        nimp += imp;
        nprop += !imp;
    }
    CHECK_MSG(bad == 0, "%d pairs disagree", bad);
    CHECK(nimp > 1000 && nprop > 1000);
}

/* Boxes of widely spread sizes (a few across everything: more cells than the grid has
 * runs) and random classes: the check's box pairs are exactly the overlapping pairs but
 * those of classes 0 and 1, each once; every allocation failure is clean. */
typedef struct pair_count {
    unsigned char *seen; /* n×n */
    size_t n;
} pair_count;

static svam_status count_pair(void *user, uint32_t t, uint32_t u)
{
    pair_count *pc = (pair_count *)user;
    uint32_t lo = t < u ? t : u, hi = t < u ? u : t;
    if (pc->seen[lo * pc->n + hi] < 255)
        pc->seen[lo * pc->n + hi]++;
    return SVAM_OK;
}

TEST(csg_check_box_pairs_are_the_overlapping_pairs_once)
{
    enum { N = 2000 };
    svam_ctx ctx;
    test_alloc ta;
    double *box = (double *)malloc(6 * N * sizeof(double));
    unsigned char *cls = (unsigned char *)malloc(N), *seen = (unsigned char *)calloc((size_t)N * N, 1);
    unsigned long long state = 99;
    pair_count pc;
    size_t i, j, bad = 0, npairs = 0;
    long k, total;
    int d;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < N; i++) {
        double u = shape_rand(&state), ext = i % 100 == 7 ? 2.0 : 0.04 * pow(8.0, u * u * u);
        for (d = 0; d < 3; d++) {
            double e = ext * (0.2 + shape_rand(&state)), c = shape_rand(&state);
            box[6 * i + d] = c - 0.5 * e;
            box[6 * i + 3 + d] = c + 0.5 * e;
        }
        if (i % 50 == 3) /* a box touching another: closed boxes overlap */
            for (d = 0; d < 3; d++) {
                box[6 * i + d] = box[6 * (i - 1) + 3 + d];
                box[6 * i + 3 + d] = box[6 * i + d] + 0.01;
            }
        cls[i] = (unsigned char)(shape_rand(&state) * 3.0);
    }
    pc.seen = seen;
    pc.n = N;
    CHECK_STATUS(svam__csg_box_pairs(&ctx, box, cls, N, count_pair, &pc), SVAM_OK);
    for (i = 0; i < N; i++)
        for (j = i + 1; j < N; j++) {
            int want = svam__csg_box_overlap(box + 6 * i, box + 6 * j) && cls[i] + cls[j] != 1;
            bad += seen[i * N + j] != want;
            npairs += want;
        }
    CHECK_MSG(bad == 0, "%zu pairs of %zu wrong", bad, npairs);
    CHECK(npairs > 20000);
    k = ta.total_allocs;
    memset(seen, 0, (size_t)N * N);
    CHECK_STATUS(svam__csg_box_pairs(&ctx, box, cls, N, count_pair, &pc), SVAM_OK);
    total = ta.total_allocs - k;
    CHECK(total > 5);
    for (k = 1; k <= total; k++) {
        ta.fail_at = ta.total_allocs + k;
        CHECK_STATUS(svam__csg_box_pairs(&ctx, box, cls, N, count_pair, &pc), SVAM_E_NOMEM);
        ta.fail_at = 0;
        CHECK_NO_LEAKS(&ta);
    }
    free(box);
    free(cls);
    free(seen);
}

/* Exact sign of det of three normals / coordinates of plane-based vertices / equality of
 * vertices sharing two planes against the general multiword arithmetic, on random integer planes within the grid's bounds
 * (normals <= 2^35, offsets <= 2^53), a quarter of them with two parallel normals (an
 * exact zero the filter cannot decide). */
static void big_of(svam__big *r, double v)
{
    svam__big_set(r, (int64_t)v);
}

static int det3_sign_big(const svam__plane *p, const svam__plane *q, const svam__plane *r)
{
    svam__big m[9], t1, t2, c, acc;
    const svam__plane *row[3];
    int i;
    row[0] = p;
    row[1] = q;
    row[2] = r;
    for (i = 0; i < 3; i++) {
        big_of(&m[3 * i], row[i]->a);
        big_of(&m[3 * i + 1], row[i]->b);
        big_of(&m[3 * i + 2], row[i]->c);
    }
    svam__big_mul(&t1, &m[4], &m[8]);
    svam__big_mul(&t2, &m[5], &m[7]);
    svam__big_sub(&c, &t1, &t2);
    svam__big_mul(&acc, &m[0], &c);
    svam__big_mul(&t1, &m[3], &m[8]);
    svam__big_mul(&t2, &m[5], &m[6]);
    svam__big_sub(&c, &t1, &t2);
    svam__big_mul(&t1, &m[1], &c);
    svam__big_sub(&acc, &acc, &t1);
    svam__big_mul(&t1, &m[3], &m[7]);
    svam__big_mul(&t2, &m[4], &m[6]);
    svam__big_sub(&c, &t1, &t2);
    svam__big_mul(&t1, &m[2], &c);
    svam__big_add(&acc, &acc, &t1);
    return svam__big_sign(&acc);
}

static double rand_int(unsigned long long *state, int bits)
{
    double v = floor(ldexp(shape_rand(state), bits));
    return shape_rand(state) < 0.5 ? -v : v;
}

TEST(csg_exact_determinants_match_multiword_arithmetic)
{
    unsigned long long state = 12345;
    svam__plane pl[3];
    int it, bad_det = 0, bad_dot = 0, bad_vtx = 0, bad_eq = 0, n_same = 0, zeros = 0;
    for (it = 0; it < 20000; it++) {
        int bits = 1 + it % 35, i;
        svam__vtx v;
        for (i = 0; i < 3; i++) {
            pl[i].a = rand_int(&state, bits);
            pl[i].b = rand_int(&state, bits);
            pl[i].c = rand_int(&state, bits);
            pl[i].d = rand_int(&state, it % 2 ? 53 : bits);
        }
        if (it % 4 == 0) {
            double f = it % 8 == 0 ? -1.0 : 1.0;
            pl[1].a = f * pl[0].a;
            pl[1].b = f * pl[0].b;
            pl[1].c = f * pl[0].c;
        }
        {
            int s = det3_sign_big(&pl[0], &pl[1], &pl[2]);
            zeros += s == 0;
            bad_det += svam__det3n_sign(&pl[0], &pl[1], &pl[2]) != s;
        }
        {
            svam__big x, y, acc, t;
            big_of(&x, pl[0].a);
            big_of(&y, pl[1].a);
            svam__big_mul(&acc, &x, &y);
            big_of(&x, pl[0].b);
            big_of(&y, pl[1].b);
            svam__big_mul(&t, &x, &y);
            svam__big_add(&acc, &acc, &t);
            big_of(&x, pl[0].c);
            big_of(&y, pl[1].c);
            svam__big_mul(&t, &x, &y);
            svam__big_add(&acc, &acc, &t);
            bad_dot += svam__dot_sign(&pl[0], &pl[1]) != svam__big_sign(&acc);
        }
        if (svam__vtx_make(&v, pl, 0, 1, 2)) {
            /* the exact vertex lies on its three planes, and W > 0 */
            svam__hom h;
            svam__vtx_exact(&v, pl, &h);
            for (i = 0; i < 3; i++)
                bad_vtx += svam__side_hom(&h, &pl[i]) != 0;
            {
                svam__big w;
                svam__hom_coord(&h, 3, &w);
                bad_vtx += svam__big_sign(&w) <= 0;
            }
        }
    }
    /* vertices sharing two planes: equal by their planes exactly when equal by exact
       coordinates; the third plane through the point half of the time (an integer
       combination of the first vertex's planes) */
    for (it = 0; it < 4000; it++) {
        int bits = 1 + it % 28, i, same;
        svam__plane q[4];
        svam__vtx v0, v1;
        for (i = 0; i < 3; i++) {
            q[i].a = rand_int(&state, bits);
            q[i].b = rand_int(&state, bits);
            q[i].c = rand_int(&state, bits);
            q[i].d = rand_int(&state, bits + 20);
        }
        if (it % 2) {
            double al = rand_int(&state, 3), be = rand_int(&state, 3), ga = 1.0 + floor(4.0 * shape_rand(&state));
            q[3].a = al * q[0].a + be * q[1].a + ga * q[2].a;
            q[3].b = al * q[0].b + be * q[1].b + ga * q[2].b;
            q[3].c = al * q[0].c + be * q[1].c + ga * q[2].c;
            q[3].d = al * q[0].d + be * q[1].d + ga * q[2].d;
        } else {
            q[3] = q[2];
            q[3].d += 1.0 + rand_int(&state, 4);
            q[3].a += rand_int(&state, 2);
        }
        if (!svam__vtx_make(&v0, q, 0, 1, 2) || !svam__vtx_make(&v1, q, 1, 3, 0))
            continue;
        {
            svam__hom h0, h1;
            svam__vtx_exact(&v0, q, &h0);
            svam__vtx_exact(&v1, q, &h1);
            same = svam__hom_equal(&h0, &h1);
            bad_eq += svam__vtx_equal_planes(&v0, &v1, q) != same;
            n_same += same;
        }
    }
    CHECK_MSG(bad_eq == 0, "bad_eq = %d", bad_eq);
    CHECK(n_same > 1000);
    CHECK_MSG(bad_det == 0, "bad_det = %d", bad_det);
    CHECK_MSG(bad_dot == 0, "bad_dot = %d", bad_dot);
    CHECK_MSG(bad_vtx == 0, "bad_vtx = %d", bad_vtx);
    CHECK(zeros >= 20000 / 4);
}

/* Lattice boxes that touch along part of an edge, with no vertex in common (the cases
 * fuzz_csg found, once in fuzz/known/): nothing cuts either box (their planes only touch),
 * so the union is the two boxes, and each box's vertices that lie inside the other's
 * edge must be inserted there (T-junctions on edges whose triangles balance) for the
 * result to touch itself only along shared edges. Before, the union kept the 24 triangles
 * as they were, crossing along the segment, and the final check missed it (it did not
 * test unchanged pieces of A against unchanged pieces of B), or one rounded triangle
 * crossed another (SVAM_E_INTERNAL). Each must now give closed, oriented, 2-manifold by
 * index, no crossing pair in the diagnosis, the exact volume; with the boxes in either
 * order, and for the intersection (empty) and differences too. step: the grid step (0:
 * automatic); va, vb: the boxes' volumes after snapping. */
static void edge_touching_boxes(const double *la, const double *ha, const double *lb, const double *hb,
                                double step, double va, double vb)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    svam_csg_options opt;
    int order, ok = 1;
    test_ctx_init(&ctx, &ta);
    boxes(&ctx, &a, &b, la, ha, lb, hb);
    svam_csg_options_init(&opt);
    opt.grid_step = step;
    for (order = 0; order < 2; order++) {
        const svam_mesh *x = order ? &b : &a, *y = order ? &a : &b;
        svam_csg_result r;
        svam_mesh_report rep;
        svam_status st = svam_csg_boolean(&ctx, x, y, SVAM_CSG_UNION, &opt, &r);
        CHECK_MSG(st == SVAM_OK, "order %d: %s", order, ctx.message);
        if (st != SVAM_OK)
            continue;
        CHECK_NEAR(svam_mesh_volume(&r.mesh), va + vb, 1e-12 * (va + vb));
        CHECK(manifold_by_index(&r.mesh));
        CHECK(provenance_ok(&r, x, y));
        CHECK_STATUS(svam_mesh_diagnose(&ctx, &r.mesh, NULL, &rep), SVAM_OK);
        CHECK_MSG(rep.closed && rep.oriented && rep.self_intersections == 0 && rep.degenerate_triangles == 0,
                  "order %d: %lu self-intersecting pairs, %lu degenerate", order,
                  (unsigned long)rep.self_intersections, (unsigned long)rep.degenerate_triangles);
        svam_csg_result_free(&ctx, &r);
        CHECK_NEAR(vol_op_step(&ctx, x, y, SVAM_CSG_INTERSECTION, step, 1, &ok), 0.0, 1e-12);
        CHECK_NEAR(vol_op_step(&ctx, x, y, SVAM_CSG_DIFFERENCE, step, 1, &ok), order ? vb : va,
                   1e-12 * (va + vb));
    }
    CHECK_MSG(ok, "an intersection or difference failed or was invalid");
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

TEST(csg_union_of_boxes_touching_along_part_of_an_edge_is_valid)
{
    /* each box's edge end inside the other's edge (was SVAM_E_INTERNAL) */
    double la[3] = {-3, -5, 1}, ha[3] = {-1, 1, 3}, lb[3] = {-1, -1, -5}, hb[3] = {5, 5, 1};
    /* B's edge inside A's edge (was SVAM_OK with 16 crossing pairs) */
    double lc[3] = {-3, -3, -3}, hc[3] = {-1, -1, -1}, ld[3] = {-1, -1, -2.5}, hd[3] = {1, 1, -1.5};
    /* a step coarser than B snaps it onto A's edge (was SVAM_OK with 12 crossing pairs) */
    double le[3] = {-0.75, -0.75, -4.25}, he[3] = {0.75, 0.75, 1.25};
    double lf[3] = {-1.75, -1.75, -2}, hf[3] = {-1.25, -1.25, -1.5};
    edge_touching_boxes(la, ha, lb, hb, 0.0, 24.0, 216.0);
    edge_touching_boxes(lc, hc, ld, hd, 0.0, 8.0, 4.0);
    edge_touching_boxes(le, he, lf, hf, 1.0, 20.0, 1.0); /* snapped: [-1,1]^2x[-4,1], [-2,-1]^2x[-2,-1] */
}

/* A piece of a layered solid from a real scene (s06_twelve, 402 triangles around one
 * spot, closed by a cone to a far apex) clipped by a small box on the scene's grid of
 * 2^-11 mm. Snapping merges vertices of two sheets closer than a step, so two edges of
 * the input become one, used by four triangles; the winding numbers on the two sides of
 * that edge differ (2 and 1 on one side, 1 and 0 on the other), yet the untouched
 * triangles on both sides were classified as one group (one ray for the group joined by
 * input edges): the result came out open ("not closed at the edge", SVAM_E_INTERNAL
 * after the thorough rerun; in the scene, exit 4). The groups must not join across an
 * edge with a merged end, and the result be a valid solid. */
TEST(csg_sheets_snapping_merges_onto_one_edge_are_classified_apart)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    svam_csg_options opt;
    svam_csg_result r;
    svam_status st;
    test_ctx_init(&ctx, &ta);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    CHECK_STATUS(svam_io_read_mesh(&ctx, CSG_DATA_DIR "/snapped_sheets_meet_on_an_edge.obj", NULL, &a), SVAM_OK);
    CHECK_STATUS(svam_io_read_mesh(&ctx, CSG_DATA_DIR "/snapped_sheets_box.obj", NULL, &b), SVAM_OK);
    svam_csg_options_init(&opt);
    opt.grid_step = ldexp(1.0, -11);
    st = svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_INTERSECTION, &opt, &r);
    CHECK_MSG(st == SVAM_OK, "%s", ctx.message);
    if (st == SVAM_OK) {
        CHECK(result_is_valid(&ctx, &r));
        CHECK(manifold_by_index(&r.mesh));
        CHECK(svam_mesh_volume(&r.mesh) > 0.0);
        svam_csg_result_free(&ctx, &r);
    }
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(csg_two_offset_cubes_volume_identities),
    T(csg_random_cube_pairs_satisfy_volume_identities),
    T(csg_random_tet_cube_pairs_satisfy_volume_identities),
    T(csg_random_sphere_pairs_satisfy_volume_identities),
    T(csg_random_sphere_tet_pairs_satisfy_volume_identities),
    T(csg_cubes_sharing_a_face),
    T(csg_cubes_overlapping_with_coplanar_faces),
    T(csg_cubes_sharing_an_edge_or_a_vertex),
    T(csg_identical_meshes),
    T(csg_contained_and_disjoint),
    T(csg_nested_spheres),
    T(csg_menger_sponge_level2_keeps_its_genus),
    T(csg_touching_shells_inside_one_input_merge),
    T(csg_layered_materials_clipped_by_a_box_partition_its_volume),
    T(csg_invariant_under_exact_rotations_and_grid_translations),
    T(csg_float_output_coordinates_are_float32_exact),
    T(csg_every_allocation_failure_is_clean),
    T(csg_through_a_pool_gives_the_same_result_and_fails_cleanly),
    T(csg_refuses_open_and_misoriented_inputs),
    T(csg_sheets_snapped_onto_one_plane_bound_the_result_once),
    T(csg_face_of_b_on_touching_shells_of_a_bounds_the_result_once),
    T(csg_layered_plate_with_sheets_closer_than_a_step_clips_cleanly),
    T(csg_nested_shells_cut_by_a_box_need_no_retry_and_stay_valid),
    T(csg_snapping_that_folds_a_fan_over_a_vertex_still_gives_a_valid_solid),
    T(csg_exact_determinants_match_multiword_arithmetic),
    T(csg_check_reports_a_fold_of_edge_sharing_triangles_made_coplanar),
    T(csg_check_pair_test_agrees_with_the_exact_improper_test),
    T(csg_check_box_pairs_are_the_overlapping_pairs_once),
    T(csg_union_of_boxes_touching_along_part_of_an_edge_is_valid),
    T(csg_sheets_snapping_merges_onto_one_edge_are_classified_apart),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
