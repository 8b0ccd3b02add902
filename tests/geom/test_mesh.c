/* tests/geom/test_mesh.c — mesh core: exact diagnosis counts on hand-built meshes,
 * repairs, BVH against brute force, allocation-failure injection, `svam check`. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "svam/io.h"
#include <fcntl.h>
#include <unistd.h>
#include "mesh_gen.h"
#include "repair_util.h"
#include "svam/mesh.h"
#include "geom/internal.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

static int report_is_clean(const svam_mesh_report *r)
{
    return r->boundary_edges == 0 && r->nonmanifold_edges == 0 && r->misoriented_edges == 0 &&
           r->nonmanifold_vertices == 0 && r->degenerate_triangles == 0 &&
           r->duplicate_triangles == 0 && r->self_intersections == 0;
}

TEST(mesh_cube_is_a_valid_solid_with_exact_volume)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.struct_size == sizeof r);
    CHECK(r.triangles == 12 && r.vertices == 8 && r.unreferenced_vertices == 0);
    CHECK(report_is_clean(&r));
    CHECK(r.self_intersections_tested == 1);
    CHECK(r.shells == 1 && r.closed && r.oriented && r.outward);
    CHECK(r.volume == 1.0);
    CHECK(r.bbox[0] == 0 && r.bbox[1] == 0 && r.bbox[2] == 0);
    CHECK(r.bbox[3] == 1 && r.bbox[4] == 1 && r.bbox[5] == 1);
    CHECK(r.first_boundary_edge[0] == SVAM_NONE && r.first_intersecting_pair[0] == SVAM_NONE);
    CHECK(svam_mesh_report_is_solid(&r));
    gen_free(&g);
}

TEST(mesh_volume_is_exact_far_from_the_origin)
{
    gen_mesh g;
    gen_init(&g);
    /* terms relative to the bbox centre stay exact where raw det[a,b,c] would round */
    gen_cube(&g, 1e9 + 0.5, -3e9, 7e8, 2, 0);
    CHECK(svam_mesh_volume(&g.m) == 8.0);
    gen_free(&g);
    /* coordinates below the exact range (2^-300) take the compensated path */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 0x1p-310, 0);
    CHECK(svam_mesh_volume(&g.m) == 0x1p-930);
    gen_free(&g);
    /* inverting every triangle negates the exact sum: the rounding is symmetric */
    {
        gen_mesh h;
        double v;
        gen_init(&g);
        gen_init(&h);
        gen_cube(&g, 0.1, 0.2, 0.3, 0.7, 0);
        gen_cube(&h, 0.1, 0.2, 0.3, 0.7, 1);
        v = svam_mesh_volume(&g.m);
        CHECK(v == -svam_mesh_volume(&h.m) && fabs(v - 0.343) < 1e-15);
        gen_free(&h);
        gen_free(&g);
    }
}

/* tetrahedron (o, o+x, o+y, o+z), outward */
static void gen_tet(gen_mesh *g, double ox, double oy, double oz)
{
    uint32_t a = gen_vertex(g, ox, oy, oz), b = gen_vertex(g, ox + 1, oy, oz);
    uint32_t c = gen_vertex(g, ox, oy + 1, oz), d = gen_vertex(g, ox, oy, oz + 1);
    gen_triangle(g, a, c, b);
    gen_triangle(g, a, b, d);
    gen_triangle(g, a, d, c);
    gen_triangle(g, b, c, d);
}

TEST(mesh_volume_is_the_exactly_rounded_sum_despite_cancellation)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    /* two unit tets 2^41 apart on either side of the origin: each determinant is about
     * 2^123 and they cancel down to 1 per tet; about the bbox centre (the origin) doubles
     * would lose everything */
    gen_tet(&g, 0x1p40, 0x1p40, 0x1p40);
    gen_tet(&g, -0x1p40, -0x1p40, -0x1p40);
    CHECK(svam_mesh_volume(&g.m) == 2.0 / 6.0);
    r = diagnose_ok(&g.m);
    CHECK(r.volume == 2.0 / 6.0 && r.outward && r.shells == 2);
    /* a shell's sign is decided exactly as well: invert the second tet */
    {
        uint32_t x = g.m.T[3 * 4 + 1];
        size_t t;
        for (t = 4; t < 8; t++)
            x = g.m.T[3 * t + 1], g.m.T[3 * t + 1] = g.m.T[3 * t + 2], g.m.T[3 * t + 2] = x;
    }
    r = diagnose_ok(&g.m);
    CHECK(r.volume == 0.0 && !r.outward && r.first_inverted_shell_triangle == 4);
    gen_free(&g);
}

TEST(mesh_volume_matches_integer_arithmetic_on_random_soups)
{
    unsigned long long state = 77;
    int trial;
    for (trial = 0; trial < 20; trial++) {
        gen_mesh g;
        long long sum = 0, c[9];
        size_t t;
        int k;
        /* coordinates: integers below 2^16 scaled by 2^-trial (dyadic: exact) */
        double scale = ldexp(1.0, -trial);
        gen_init(&g);
        for (t = 0; t < 1000; t++) {
            uint32_t id[3];
            for (k = 0; k < 9; k++) {
                state = state * 6364136223846793005ull + 1442695040888963407ull;
                c[k] = (long long)(state >> 47) - 65536; /* in [-2^16, 2^16) */
            }
            for (k = 0; k < 3; k++)
                id[k] = gen_vertex(&g, (double)c[3 * k] * scale, (double)c[3 * k + 1] * scale,
                                   (double)c[3 * k + 2] * scale);
            gen_triangle(&g, id[0], id[1], id[2]);
            sum += c[0] * (c[4] * c[8] - c[5] * c[7]) - c[1] * (c[3] * c[8] - c[5] * c[6]) +
                   c[2] * (c[3] * c[7] - c[4] * c[6]);
        }
        /* the exact integer sum, rounded once, then /6 and the scale^3 (exact) */
        CHECK_MSG(svam_mesh_volume(&g.m) == ldexp((double)sum / 6.0, -3 * trial),
                  "trial %d: %.17g vs %.17g", trial, svam_mesh_volume(&g.m),
                  ldexp((double)sum / 6.0, -3 * trial));
        gen_free(&g);
    }
}

TEST(mesh_open_cube_has_four_boundary_edges)
{
    gen_mesh g;
    svam_mesh_report r;
    char text[256];
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    /* drop the top face (triangles 2 and 3): its four sides become boundary edges, the
     * diagonal 4-7 disappears */
    memmove(g.m.T + 6, g.m.T + 12, 8 * 3 * sizeof(uint32_t));
    g.m.nt = 10;
    r = diagnose_ok(&g.m);
    CHECK(r.boundary_edges == 4);
    CHECK(r.nonmanifold_edges == 0 && r.misoriented_edges == 0 && r.nonmanifold_vertices == 0);
    CHECK(!r.closed && r.oriented && !r.outward && r.shells == 1);
    CHECK(r.first_boundary_edge[0] == 4 && r.first_boundary_edge[1] == 5);
    CHECK(!svam_mesh_report_is_solid(&r));
    svam_mesh_report_describe(&r, text, sizeof text);
    CHECK_MSG(!strcmp(text, "4 boundary edges, the mesh is open (first: vertices 4-5)"), "%s",
              text);
    gen_free(&g);
}

TEST(mesh_require_solid_names_the_component_and_defect)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_mesh_require_solid(&ctx, &g.m, "component 2 (relay.stl)"), SVAM_OK);
    g.m.nt = 10; /* drops the two x=1 triangles */
    CHECK_STATUS(svam_mesh_require_solid(&ctx, &g.m, "component 2 (relay.stl)"),
                 SVAM_E_BAD_MESH);
    CHECK_MSG(!strcmp(ctx.message, "component 2 (relay.stl): 4 boundary edges, the mesh is "
                                   "open (first: vertices 1-3)"), "%s", ctx.message);
    CHECK_NO_LEAKS(&ta);
    gen_free(&g);
}

TEST(mesh_flipped_face_has_three_misoriented_edges)
{
    gen_mesh g;
    svam_mesh_report r;
    uint32_t x;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    /* flip triangle 5: each of its three edges is now traversed in the same direction by
     * its neighbour */
    x = g.m.T[3 * 5 + 1], g.m.T[3 * 5 + 1] = g.m.T[3 * 5 + 2], g.m.T[3 * 5 + 2] = x;
    r = diagnose_ok(&g.m);
    CHECK(r.misoriented_edges == 3);
    CHECK(r.boundary_edges == 0 && r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0);
    CHECK(r.closed && !r.oriented && !r.outward);
    CHECK(r.self_intersections == 0);
    /* triangle 5 is (0,5,4): edges 0-4, 0-5, 4-5; the smallest is 0-4 */
    CHECK(r.first_misoriented_edge[0] == 0 && r.first_misoriented_edge[1] == 4);
    /* Σ det[a,b,c]/6 is taken about the origin, a vertex of the flipped triangle: its
     * tetrahedron is flat, so the (meaningless for such a mesh) volume stays 1 */
    CHECK(r.volume == 1.0);
    gen_free(&g);
}

TEST(mesh_cubes_sharing_an_edge_have_one_nonmanifold_edge)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    gen_cube(&g, 1, 1, 0, 1, 0); /* touches the first along x = y = 1 */
    r = diagnose_ok(&g.m);
    CHECK(r.vertices == 14);
    CHECK(r.nonmanifold_edges == 1);
    CHECK(r.first_nonmanifold_edge[0] == 3 && r.first_nonmanifold_edge[1] == 7);
    /* the four uses join all triangles at each end into one fan */
    CHECK(r.nonmanifold_vertices == 0);
    CHECK(r.boundary_edges == 0 && r.misoriented_edges == 0);
    CHECK(r.shells == 1 && r.closed && r.oriented && r.outward);
    /* coplanar faces meet only along the shared edge: a touch, not an intersection */
    CHECK(r.self_intersections == 0);
    CHECK(r.volume == 2.0);
    CHECK(!svam_mesh_report_is_solid(&r));
    gen_free(&g);
}

TEST(mesh_cubes_sharing_a_vertex_have_one_nonmanifold_vertex)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    gen_cube(&g, 1, 1, 1, 1, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.vertices == 15);
    CHECK(r.nonmanifold_vertices == 1 && r.first_nonmanifold_vertex == 7);
    CHECK(r.nonmanifold_edges == 0 && r.boundary_edges == 0 && r.misoriented_edges == 0);
    CHECK(r.shells == 2 && r.closed && r.oriented && r.outward);
    CHECK(r.self_intersections == 0);
    CHECK(!svam_mesh_report_is_solid(&r));
    gen_free(&g);
}

TEST(mesh_triangle_through_a_cube_cuts_exactly_eight_side_triangles)
{
    gen_mesh g;
    svam_mesh_report r;
    uint32_t a, b, c;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    /* a horizontal triangle at z = 1/2 covering the whole cross-section: it crosses both
     * triangles of each of the four side faces and none of the top or bottom */
    a = gen_vertex(&g, -1, -1, 0.5);
    b = gen_vertex(&g, 4, -1, 0.5);
    c = gen_vertex(&g, -1, 4, 0.5);
    gen_triangle(&g, a, b, c);
    r = diagnose_ok(&g.m);
    CHECK_MSG(r.self_intersections == 8, "%zu", r.self_intersections);
    CHECK(r.first_intersecting_pair[0] == 4 && r.first_intersecting_pair[1] == 12);
    CHECK(r.boundary_edges == 3 && r.shells == 2);
    gen_free(&g);
}

/* box [x0,x1]×[y0,y1]×[z0,z1] with the cube's triangulation */
static void gen_box(gen_mesh *g, double x0, double y0, double z0, double x1, double y1, double z1)
{
    size_t v0 = g->m.nv, i;
    gen_cube(g, 0, 0, 0, 1, 0);
    for (i = v0; i < g->m.nv; i++) {
        double *p = g->m.V + 3 * i;
        p[0] = p[0] ? x1 : x0;
        p[1] = p[1] ? y1 : y0;
        p[2] = p[2] ? z1 : z0;
    }
}

TEST(mesh_prism_through_a_cube_gives_exactly_sixteen_pairs)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 4, 0);
    /* a square prism piercing the top and bottom faces, strictly on the y < x side of
     * both faces' diagonals: each of its 8 side triangles crosses the y < x triangle of
     * the top face and of the bottom face, and nothing else */
    gen_box(&g, 2.5, 0.5, -1, 3.5, 1.5, 5);
    r = diagnose_ok(&g.m);
    CHECK_MSG(r.self_intersections == 16, "%zu", r.self_intersections);
    CHECK(r.first_intersecting_pair[0] == 1 && r.first_intersecting_pair[1] >= 12);
    CHECK(r.shells == 2 && r.closed && r.oriented);
    CHECK(r.volume == 64.0 + 6.0);
    gen_free(&g);
}

TEST(mesh_overlapping_cubes_intersect_and_touching_ones_do_not)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 2, 0);
    gen_cube(&g, 1, 1, 1, 2, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.self_intersections > 0);
    CHECK(r.first_intersecting_pair[0] < 12 && r.first_intersecting_pair[1] >= 12);
    CHECK(r.shells == 2 && r.closed && report_is_clean(&r) == 0);
    CHECK(!svam_mesh_report_is_solid(&r));
    gen_free(&g);
    /* the same cubes side by side, sharing a face region but no vertex: the coplanar
     * faces overlap, which is an intersection */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 2, 0);
    gen_cube(&g, 2, 1, 1, 2, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.self_intersections > 0);
    gen_free(&g);
    /* and apart by a hair: nothing */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 2, 0);
    gen_cube(&g, nextafter(2.0, 3.0), 1, 1, 2, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.self_intersections == 0 && svam_mesh_report_is_solid(&r));
    gen_free(&g);
}

TEST(mesh_hollow_cube_with_reversed_inner_surface_is_outward)
{
    gen_mesh g;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 3, 0);
    gen_cube(&g, 1, 1, 1, 1, 1); /* inner surface facing the cavity */
    r = diagnose_ok(&g.m);
    CHECK(r.shells == 2 && r.closed && r.oriented && r.outward);
    CHECK(r.volume == 26.0);
    CHECK(report_is_clean(&r) && svam_mesh_report_is_solid(&r));
    gen_free(&g);
    /* with the inner surface facing out the solid is not outward */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 3, 0);
    gen_cube(&g, 1, 1, 1, 1, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.closed && r.oriented && !r.outward && r.volume == 28.0);
    CHECK(r.first_inverted_shell_triangle == 12);
    gen_free(&g);
    /* a cube inside the cavity of a hollow cube is an island again: outward */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 5, 0);
    gen_cube(&g, 1, 1, 1, 3, 1);
    gen_cube(&g, 2, 2, 2, 1, 0);
    r = diagnose_ok(&g.m);
    CHECK(r.shells == 3 && r.outward && r.volume == 125.0 - 27.0 + 1.0);
    gen_free(&g);
}

TEST(mesh_twenty_nested_shells_get_their_nesting_parity)
{
    gen_mesh g;
    svam_mesh_report r;
    double vol = 0;
    int i, flip;
    for (flip = -1; flip < 20; flip += 7) { /* -1: all right; else shell flip inverted */
        vol = 0;
        gen_init(&g);
        for (i = 0; i < 20; i++) { /* cube i in [i, 40 - i]^3: depth i, inward when odd */
            double side = 40.0 - 2.0 * i;
            int inward = (i % 2) ^ (i == flip);
            gen_cube(&g, i, i, i, side, inward);
            vol += (inward ? -1.0 : 1.0) * side * side * side;
        }
        /* two islands in the innermost cavity (depth 19 is a cavity: i = 19 inward), one
           behind the other along x: the first one's probe ray runs along an edge of the
           second (the perturbation decides) */
        gen_cube(&g, 19.25, 19.25, 19.5, 0.5, 0);
        gen_cube(&g, 20.0, 19.25, 19.5, 0.5, 0);
        vol += 2 * 0.125;
        r = diagnose_ok(&g.m);
        CHECK(r.shells == 22 && r.closed && r.oriented);
        CHECK(r.volume == vol);
        if (flip < 0) {
            CHECK(r.outward && svam_mesh_report_is_solid(&r));
        } else {
            CHECK(!r.outward);
            CHECK_MSG(r.first_inverted_shell_triangle == 12u * (unsigned)flip,
                      "flipped shell %d: first inverted triangle %u", flip,
                      r.first_inverted_shell_triangle);
        }
        gen_free(&g);
    }
}

TEST(mesh_inverted_cube_is_not_outward)
{
    gen_mesh g;
    svam_mesh_report r;
    char text[256];
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 1);
    r = diagnose_ok(&g.m);
    CHECK(r.closed && r.oriented && !r.outward && r.volume == -1.0);
    CHECK(report_is_clean(&r) && !svam_mesh_report_is_solid(&r));
    svam_mesh_report_describe(&r, text, sizeof text);
    CHECK_MSG(strstr(text, "inside out") != NULL, "%s", text);
    gen_free(&g);
}

TEST(mesh_degenerate_and_duplicate_triangles_are_counted)
{
    gen_mesh g;
    svam_mesh_report r;
    uint32_t mid;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    gen_triangle(&g, g.m.T[9], g.m.T[10], g.m.T[11]); /* 12: duplicate of 3 */
    r = diagnose_ok(&g.m);
    CHECK(r.duplicate_triangles == 1);
    CHECK(r.first_duplicate_triangle[0] == 3 && r.first_duplicate_triangle[1] == 12);
    CHECK(r.nonmanifold_edges == 3);  /* its edges are used three times */
    CHECK(r.self_intersections == 1); /* the coincident pair */
    CHECK(r.degenerate_triangles == 0);
    gen_free(&g);

    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    gen_triangle(&g, 0, 0, 1);                /* 12: repeated vertex */
    mid = gen_vertex(&g, 0.5, 0, 0);
    gen_triangle(&g, 0, mid, 1);              /* 13: three collinear vertices */
    gen_triangle(&g, 0, gen_vertex(&g, 0, 0, 0), 1); /* 14: coincident after welding */
    r = diagnose_ok(&g.m);
    CHECK(r.degenerate_triangles == 3 && r.first_degenerate_triangle == 12);
    CHECK(r.vertices == 9);
    /* 13 keeps its edges 0-8, 8-1 (boundary) and 1-0 (now used three times) */
    CHECK(r.boundary_edges == 2 && r.nonmanifold_edges == 1);
    CHECK(r.self_intersections == 0); /* degenerate triangles are not tested */
    gen_free(&g);
}

TEST(mesh_invalid_index_is_rejected_with_the_triangle_named)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    g.m.T[3 * 7 + 2] = 8;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &g.m, NULL, &r), SVAM_E_INVALID_ARG);
    CHECK_MSG(strstr(ctx.message, "triangle 7") != NULL, "%s", ctx.message);
    CHECK(r.triangles == 0 && r.struct_size == 0);
    g.m.T[3 * 7 + 2] = 3;
    g.m.V[5] = NAN;
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &g.m, NULL, &r), SVAM_E_INVALID_ARG);
    CHECK_MSG(strstr(ctx.message, "vertex 1") != NULL, "%s", ctx.message);
    CHECK_NO_LEAKS(&ta);
    gen_free(&g);
}

TEST(mesh_skipping_the_intersection_test_is_reported)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh_report r;
    svam_diagnose_options o;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 2, 0);
    gen_cube(&g, 1, 1, 1, 2, 0);
    svam_diagnose_options_init(&o);
    o.skip_self_intersections = 1;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &g.m, &o, &r), SVAM_OK);
    CHECK(r.self_intersections == 0 && r.self_intersections_tested == 0);
    CHECK_NO_LEAKS(&ta);
    gen_free(&g);
}

TEST(mesh_empty_mesh_is_not_a_solid)
{
    svam_mesh m;
    svam_mesh_report r;
    char text[128];
    double v[3] = {1, 2, 3};
    memset(&m, 0, sizeof m);
    r = diagnose_ok(&m);
    CHECK(r.triangles == 0 && r.vertices == 0 && r.shells == 0);
    CHECK(!r.closed && !r.outward && !svam_mesh_report_is_solid(&r));
    svam_mesh_report_describe(&r, text, sizeof text);
    CHECK(!strcmp(text, "the mesh has no triangles"));
    m.V = v;
    m.nv = 1;
    r = diagnose_ok(&m);
    CHECK(r.vertices == 1 && r.unreferenced_vertices == 1 && !r.closed);
    CHECK(r.bbox[0] == 0 && r.bbox[5] == 0); /* only used vertices count */
}

/* Möbius strip of n quads: locally consistent, one misoriented edge at the seam */
static void gen_moebius(gen_mesh *g, int n)
{
    const double pi = 3.14159265358979323846;
    uint32_t a[64], b[64];
    int i;
    for (i = 0; i < n; i++) {
        double th = 2 * pi * i / n, tw = th / 2;
        double cx = 2 * cos(th), cy = 2 * sin(th);
        double dx = 0.5 * cos(tw) * cos(th), dy = 0.5 * cos(tw) * sin(th), dz = 0.5 * sin(tw);
        a[i] = gen_vertex(g, cx + dx, cy + dy, dz);
        b[i] = gen_vertex(g, cx - dx, cy - dy, -dz);
    }
    for (i = 0; i < n; i++) {
        uint32_t a1 = i + 1 < n ? a[i + 1] : b[0], b1 = i + 1 < n ? b[i + 1] : a[0];
        gen_triangle(g, a[i], b[i], b1);
        gen_triangle(g, a[i], b1, a1);
    }
}

TEST(mesh_moebius_strip_cannot_be_oriented)
{
    gen_mesh g;
    svam_mesh_report r;
    svam_repair_report rr;
    svam_mesh out;
    gen_init(&g);
    gen_moebius(&g, 8);
    r = diagnose_ok(&g.m);
    CHECK(r.misoriented_edges == 1 && r.boundary_edges == 16 && r.shells == 1);
    CHECK(r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0 && r.self_intersections == 0);
    out = repair_ok(&g.m, SVAM_REPAIR_ORIENT | SVAM_REPAIR_OUTWARD, 0, 0, &rr);
    CHECK(rr.shells_nonorientable == 1 && rr.triangles_flipped == 0);
    CHECK(rr.shells_flipped == 0 && rr.shells_outward_skipped == 1);
    CHECK(out.nt == g.m.nt && memcmp(out.T, g.m.T, 3 * g.m.nt * sizeof(uint32_t)) == 0);
    free(out.V);
    free(out.T);
    gen_free(&g);
}

typedef struct progress_log {
    int calls, cancel_at;
    double last;
    int monotone;
} progress_log;

static int on_progress(void *user, const char *stage, double f)
{
    progress_log *p = (progress_log *)user;
    (void)stage;
    p->monotone &= f >= p->last && f <= 1.0;
    p->last = f;
    return ++p->calls == p->cancel_at;
}

TEST(mesh_diagnose_reports_progress_and_can_be_cancelled)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh_report r;
    progress_log p = {0, 0, 0.0, 1};
    const double c[3] = {0, 0, 0};
    int k, total;
    gen_init(&g);
    gen_sphere(&g, c, 1.0, 64, 128); /* enough pairs for reports inside the pair loop */
    test_ctx_init(&ctx, &ta);
    ctx.progress = on_progress;
    ctx.progress_user = &p;
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &g.m, NULL, &r), SVAM_OK);
    CHECK(p.monotone && p.last == 1.0 && p.calls >= 4);
    total = p.calls;
    for (k = 1; k <= total; k++) {
        p.calls = 0;
        p.cancel_at = k;
        p.last = 0;
        CHECK_STATUS(svam_mesh_diagnose(&ctx, &g.m, NULL, &r), SVAM_E_CANCELLED);
        CHECK(r.struct_size == 0);
        CHECK_NO_LEAKS(&ta);
    }
    gen_free(&g);
}

/* Proper rotations that map the integer grid to itself: cyclic axis permutations and
 * half turns. The +x ray of the nesting test meets edges and vertices differently in
 * each, so they exercise its symbolic perturbation. */
static void rotate(svam_mesh *m, int r)
{
    size_t i;
    for (i = 0; i < m->nv; i++) {
        double *p = m->V + 3 * i, x = p[0], y = p[1], z = p[2];
        switch (r) {
        case 1: p[0] = y, p[1] = z, p[2] = x; break;
        case 2: p[0] = z, p[1] = x, p[2] = y; break;
        case 3: p[0] = -x, p[1] = -y; break;
        case 4: p[0] = -y, p[1] = -x, p[2] = -z; break; /* half turn about x = -y */
        case 5: p[0] = z + 7, p[1] = -y - 3, p[2] = x + 0.5; break;
        default: break;
        }
    }
}

static void shuffle_order(gen_mesh *g, unsigned long long seed)
{
    size_t i, nv = g->m.nv, nt = g->m.nt;
    uint32_t *perm = (uint32_t *)malloc(nv * sizeof *perm);
    double *V = (double *)malloc(3 * nv * sizeof *V);
    for (i = 0; i < nv; i++)
        perm[i] = (uint32_t)i;
    for (i = nv; i > 1; i--) {
        size_t j;
        uint32_t x;
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        j = (size_t)(seed >> 33) % i;
        x = perm[i - 1], perm[i - 1] = perm[j], perm[j] = x;
    }
    for (i = 0; i < nv; i++)
        memcpy(V + 3 * (size_t)perm[i], g->m.V + 3 * i, 3 * sizeof *V);
    memcpy(g->m.V, V, 3 * nv * sizeof *V);
    for (i = 0; i < 3 * nt; i++)
        g->m.T[i] = perm[g->m.T[i]];
    for (i = nt; i > 1; i--) { /* triangles too, each rotated cyclically */
        size_t j;
        uint32_t t[3];
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        j = (size_t)(seed >> 33) % i;
        memcpy(t, g->m.T + 3 * (i - 1), sizeof t);
        memcpy(g->m.T + 3 * (i - 1), g->m.T + 3 * j, sizeof t);
        g->m.T[3 * j] = t[(seed >> 20) % 3];
        g->m.T[3 * j + 1] = t[((seed >> 20) + 1) % 3];
        g->m.T[3 * j + 2] = t[((seed >> 20) + 2) % 3];
    }
    free(perm);
    free(V);
}

static void build_scene(gen_mesh *g, int which)
{
    const double c0[3] = {0, 0, 0}, c1[3] = {0.7, 0.3, 0.2};
    gen_init(g);
    switch (which) {
    case 0: /* hollow cube with an island in its cavity */
        gen_cube(g, 0, 0, 0, 5, 0);
        gen_cube(g, 1, 1, 1, 3, 1);
        gen_cube(g, 2, 2, 2, 1, 0);
        break;
    case 1: /* inner surface facing the wrong way */
        gen_cube(g, 0, 0, 0, 3, 0);
        gen_cube(g, 1, 1, 1, 1, 0);
        break;
    case 2:
        gen_cube(g, 0, 0, 0, 4, 0);
        gen_box(g, 2.5, 0.5, -1, 3.5, 1.5, 5);
        break;
    case 3:
        gen_sphere(g, c0, 1.0, 8, 10);
        gen_sphere(g, c1, 0.8, 7, 9);
        break;
    default: /* cubes sharing an edge and a vertex, plus a flipped face */
        gen_cube(g, 0, 0, 0, 1, 0);
        gen_cube(g, 1, 1, 0, 1, 0);
        gen_cube(g, 2, 2, 1, 1, 0);
        {
            uint32_t x = g->m.T[3 * 30 + 1];
            g->m.T[3 * 30 + 1] = g->m.T[3 * 30 + 2], g->m.T[3 * 30 + 2] = x;
        }
        break;
    }
}

static int same_counts(const svam_mesh_report *a, const svam_mesh_report *b)
{
    return a->triangles == b->triangles && a->vertices == b->vertices &&
           a->boundary_edges == b->boundary_edges && a->nonmanifold_edges == b->nonmanifold_edges &&
           a->misoriented_edges == b->misoriented_edges &&
           a->nonmanifold_vertices == b->nonmanifold_vertices &&
           a->degenerate_triangles == b->degenerate_triangles &&
           a->duplicate_triangles == b->duplicate_triangles &&
           a->self_intersections == b->self_intersections && a->shells == b->shells &&
           a->closed == b->closed && a->oriented == b->oriented && a->outward == b->outward;
}

TEST(mesh_counts_are_invariant_under_rotation_and_renumbering)
{
    int which, r;
    for (which = 0; which < 5; which++) {
        gen_mesh g;
        svam_mesh_report ref, got;
        build_scene(&g, which);
        ref = diagnose_ok(&g.m);
        for (r = 1; r <= 5; r++) {
            rotate(&g.m, r);
            got = diagnose_ok(&g.m);
            CHECK_MSG(same_counts(&ref, &got), "scene %d rotation %d", which, r);
            if (ref.closed && ref.oriented) /* otherwise the volume depends on the origin */
                CHECK_NEAR(got.volume, ref.volume, 1e-12);
        }
        shuffle_order(&g, 1000u + (unsigned)which);
        got = diagnose_ok(&g.m);
        CHECK_MSG(same_counts(&ref, &got), "scene %d renumbered", which);
        if (ref.closed && ref.oriented) /* exact sums: bit for bit, whatever the order */
            CHECK(got.volume == ref.volume);
        gen_free(&g);
    }
}

/* ---- repairs ---------------------------------------------------------------------- */

TEST(mesh_repair_orient_fixes_a_flipped_face)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh out;
    svam_mesh_report r;
    uint32_t x;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    x = g.m.T[3 * 5 + 1], g.m.T[3 * 5 + 1] = g.m.T[3 * 5 + 2], g.m.T[3 * 5 + 2] = x;
    out = repair_ok(&g.m, SVAM_REPAIR_ORIENT, 0, 0, &rr);
    CHECK(rr.triangles_flipped == 1 && rr.shells_nonorientable == 0 && rr.shells_flipped == 0);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r) && r.volume == 1.0);
    free_plain(&out);
    /* flipped seed: the consistent orientation is inward, OUTWARD turns the shell */
    x = g.m.T[3 * 5 + 1], g.m.T[3 * 5 + 1] = g.m.T[3 * 5 + 2], g.m.T[3 * 5 + 2] = x;
    x = g.m.T[1], g.m.T[1] = g.m.T[2], g.m.T[2] = x;
    out = repair_ok(&g.m, SVAM_REPAIR_ORIENT | SVAM_REPAIR_OUTWARD, 0, 0, &rr);
    CHECK(rr.triangles_flipped == 11 && rr.shells_flipped == 1);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r) && r.volume == 1.0);
    CHECK(out.T[0] == g.m.T[0] && out.T[1] == g.m.T[2] && out.T[2] == g.m.T[1]);
    free_plain(&out);
    gen_free(&g);
}

TEST(mesh_repair_outward_flips_inverted_shells_by_nesting)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh out;
    svam_mesh_report r;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 1);
    out = repair_ok(&g.m, SVAM_REPAIR_OUTWARD, 0, 0, &rr);
    CHECK(rr.shells_flipped == 1 && rr.shells_outward_skipped == 0);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r) && r.volume == 1.0);
    free_plain(&out);
    gen_free(&g);
    /* hollow cube with both surfaces outward: only the inner one is flipped */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 3, 0);
    gen_cube(&g, 1, 1, 1, 1, 0);
    out = repair_ok(&g.m, SVAM_REPAIR_OUTWARD, 0, 0, &rr);
    CHECK(rr.shells_flipped == 1);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r) && r.volume == 26.0);
    CHECK(memcmp(out.T, g.m.T, 36 * sizeof(uint32_t)) == 0);
    free_plain(&out);
    gen_free(&g);
    /* an open shell is left alone and counted */
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 1);
    g.m.nt = 11;
    out = repair_ok(&g.m, SVAM_REPAIR_OUTWARD, 0, 0, &rr);
    CHECK(rr.shells_flipped == 0 && rr.shells_outward_skipped == 1);
    CHECK(memcmp(out.T, g.m.T, 33 * sizeof(uint32_t)) == 0);
    free_plain(&out);
    gen_free(&g);
}

TEST(mesh_repair_weld_merges_split_vertices)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh out;
    svam_mesh_report r;
    size_t i;
    gen_init(&g);
    gen_cube_soup(&g, 0, 0, 0, 1);
    r = diagnose_ok(&g.m); /* the diagnosis welds by itself */
    CHECK(r.vertices == 8 && svam_mesh_report_is_solid(&r));
    out = repair_ok(&g.m, SVAM_REPAIR_WELD, 0, 0, &rr);
    CHECK(rr.vertices_welded == 28 && out.nv == 8 && out.nt == 12);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r) && r.volume == 1.0);
    free_plain(&out);
    /* moved by a nanometre: exact welding cannot close it, near welding can */
    for (i = 0; i < g.m.nv; i += 5)
        g.m.V[3 * i] += 1e-9;
    r = diagnose_ok(&g.m);
    CHECK(r.boundary_edges > 0);
    out = repair_ok(&g.m, SVAM_REPAIR_WELD, 0, 0, &rr);
    r = diagnose_ok(&out);
    CHECK(!r.closed);
    free_plain(&out);
    out = repair_ok(&g.m, SVAM_REPAIR_WELD_NEAR, 1e-6, 0, &rr);
    CHECK(rr.vertices_welded_near == 28 && out.nv == 8);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r));
    /* clusters keep the coordinates of their smallest-index vertex */
    CHECK(out.V[0] == g.m.V[0] && out.V[1] == g.m.V[1] && out.V[2] == g.m.V[2]);
    free_plain(&out);
    gen_free(&g);
}

TEST(mesh_repair_near_weld_links_chains_and_keeps_far_points)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh out;
    gen_init(&g);
    /* 0 - 1 - 2 each 0.6·tol apart (a chain: one cluster), 3 at 1.5·tol from 2 (apart) */
    gen_vertex(&g, 0, 0, 0);
    gen_vertex(&g, 0.6e-3, 0, 0);
    gen_vertex(&g, 1.2e-3, 0, 0);
    gen_vertex(&g, 1.2e-3, 1.5e-3, 0);
    gen_vertex(&g, 5, 5, 5);
    gen_triangle(&g, 0, 3, 4);
    gen_triangle(&g, 2, 3, 4);
    gen_triangle(&g, 1, 4, 3);
    out = repair_ok(&g.m, SVAM_REPAIR_WELD_NEAR, 1e-3, 0, &rr);
    CHECK(rr.vertices_welded_near == 2 && out.nv == 3);
    CHECK(out.V[0] == 0 && out.V[3] == 1.2e-3 && out.V[4] == 1.5e-3);
    CHECK(out.T[0] == 0 && out.T[3] == 0 && out.T[6] == 0);
    free_plain(&out);
    gen_free(&g);
}

TEST(mesh_repair_drops_degenerate_duplicate_and_unused)
{
    gen_mesh g;
    svam_repair_report rr;
    svam_mesh out;
    svam_mesh_report r;
    uint32_t mid;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    gen_triangle(&g, 0, 0, 1);
    mid = gen_vertex(&g, 0.5, 0, 0);
    gen_triangle(&g, 0, mid, 1);
    gen_triangle(&g, g.m.T[9], g.m.T[10], g.m.T[11]);
    gen_triangle(&g, g.m.T[11], g.m.T[10], g.m.T[9]); /* same set, other orientation */
    out = repair_ok(&g.m, SVAM_REPAIR_DEGENERATE | SVAM_REPAIR_DUPLICATES |
                              SVAM_REPAIR_UNREFERENCED, 0, 0, &rr);
    CHECK(rr.degenerate_removed == 2 && rr.duplicates_removed == 2);
    CHECK(rr.unreferenced_removed == 1 && out.nv == 8 && out.nt == 12);
    CHECK(memcmp(out.T, g.m.T, 36 * sizeof(uint32_t)) == 0);
    r = diagnose_ok(&out);
    CHECK(svam_mesh_report_is_solid(&r));
    free_plain(&out);
    gen_free(&g);
}

TEST(mesh_repair_rejects_bad_tolerance)
{
    gen_mesh g;
    svam_ctx ctx;
    test_alloc ta;
    svam_repair_options o;
    svam_repair_report rr;
    svam_mesh out;
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    test_ctx_init(&ctx, &ta);
    svam_repair_options_init(&o);
    o.flags = SVAM_REPAIR_WELD_NEAR;
    o.weld_tolerance = -1; /* 0 is automatic */
    CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &out, &rr), SVAM_E_INVALID_ARG);
    CHECK(out.V == NULL && out.nt == 0);
    o.weld_tolerance = NAN;
    CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &out, &rr), SVAM_E_INVALID_ARG);
    CHECK_MSG(strstr(ctx.message, "tolerance") != NULL, "%s", ctx.message);
    /* a grid of cells that small cannot be indexed */
    g.m.V[3 * 7] = 1e300;
    o.weld_tolerance = 1e-300;
    CHECK_STATUS(svam_mesh_repair(&ctx, &g.m, &o, &out, &rr), SVAM_E_INVALID_ARG);
    CHECK_MSG(strstr(ctx.message, "too small") != NULL, "%s", ctx.message);
    CHECK_NO_LEAKS(&ta);
    gen_free(&g);
}

/* ---- spheres, BVH ----------------------------------------------------------------- */

static int degenerate_tri(const svam_mesh *m, size_t t)
{
    const uint32_t *f = m->T + 3 * t;
    return svam__collinear3(m->V + 3 * (size_t)f[0], m->V + 3 * (size_t)f[1],
                            m->V + 3 * (size_t)f[2]);
}

static size_t brute_force_intersections(const svam_mesh *m)
{
    svam_ctx ctx;
    svam__topo tp;
    size_t a, b, n = 0;
    svam_ctx_init(&ctx);
    if (svam__topo_build(&ctx, m, &tp) != SVAM_OK)
        return (size_t)-1;
    for (a = 0; a < m->nt; a++)
        for (b = a + 1; b < m->nt; b++) {
            const double *A[3], *B[3];
            if (degenerate_tri(m, a) || degenerate_tri(m, b))
                continue; /* not tested by the diagnosis */
            uint64_t ia[3], ib[3];
            int k;
            for (k = 0; k < 3; k++) {
                A[k] = m->V + 3 * (size_t)m->T[3 * a + (size_t)k];
                B[k] = m->V + 3 * (size_t)m->T[3 * b + (size_t)k];
                ia[k] = tp.tw[3 * a + (size_t)k];
                ib[k] = tp.tw[3 * b + (size_t)k];
            }
            n += (size_t)svam_tri_tri_improper(A, ia, B, ib);
        }
    svam__topo_free(&ctx, &tp);
    return n;
}

TEST(mesh_sphere_is_solid_and_overlapping_spheres_match_brute_force)
{
    gen_mesh g;
    svam_mesh_report r;
    const double c0[3] = {0, 0, 0}, c1[3] = {0.7, 0.3, 0.2};
    const double pi = 3.14159265358979323846;
    size_t brute;
    gen_init(&g);
    gen_sphere(&g, c0, 1.0, 12, 16);
    r = diagnose_ok(&g.m);
    CHECK(svam_mesh_report_is_solid(&r));
    CHECK(r.triangles == 2 * 16 * 11 && r.vertices == 2 + 11 * 16);
    CHECK(r.volume > 0.9 * 4.0 / 3.0 * pi && r.volume < 4.0 / 3.0 * pi);
    gen_sphere(&g, c1, 0.8, 10, 14);
    r = diagnose_ok(&g.m);
    brute = brute_force_intersections(&g.m);
    CHECK(r.shells == 2 && brute > 0);
    CHECK_MSG(r.self_intersections == brute, "bvh %zu vs brute force %zu", r.self_intersections,
              brute);
    gen_free(&g);
}

TEST(mesh_intersections_match_brute_force_on_random_grid_triangles)
{
    /* triangles on small integer grids: coplanar, collinear, touching and shared
     * vertices everywhere, the cases where shortcuts go wrong */
    unsigned long long state = 4242;
    int trial;
    for (trial = 0; trial < 30; trial++) {
        gen_mesh g;
        svam_mesh_report r;
        size_t t, brute;
        int k;
        gen_init(&g);
        for (t = 0; t < 60; t++) {
            uint32_t id[3];
            for (k = 0; k < 3; k++) {
                double c[3];
                int q;
                for (q = 0; q < 3; q++) {
                    state = state * 6364136223846793005ull + 1442695040888963407ull;
                    c[q] = (double)((state >> 33) % (unsigned)(4 + 6 * (trial % 3)));
                }
                /* half the trials on a tilted plane z = x + 2y (exactly coplanar sets) */
                if (trial % 2)
                    c[2] = c[0] + 2 * c[1];
                id[k] = gen_vertex(&g, c[0], c[1], c[2]);
            }
            gen_triangle(&g, id[0], id[1], id[2]);
        }
        r = diagnose_ok(&g.m);
        brute = brute_force_intersections(&g.m);
        CHECK_MSG(r.self_intersections == brute, "trial %d: %zu vs brute force %zu", trial,
                  r.self_intersections, brute);
        gen_free(&g);
    }
}

typedef struct pair_list {
    size_t n;
    unsigned long long sum; /* order-free fingerprint of the pairs */
} pair_list;

static svam_status collect_pair(void *user, uint32_t i, uint32_t j)
{
    pair_list *p = (pair_list *)user;
    p->n++;
    p->sum += (unsigned long long)i * 1000003ull + j * 7ull + (unsigned long long)i * j;
    return i < j ? SVAM_OK : SVAM_E_INTERNAL;
}

static svam_status count_hit(void *user, uint32_t i)
{
    (void)i;
    ++*(size_t *)user;
    return SVAM_OK;
}

static svam_status count_pair(void *user, uint32_t i, uint32_t j)
{
    (void)i, (void)j;
    ++*(size_t *)user;
    return SVAM_OK;
}

static int overlap(const double *a, const double *b)
{
    int k;
    for (k = 0; k < 3; k++)
        if (a[k] > b[k + 3] || b[k] > a[k + 3])
            return 0;
    return 1;
}

TEST(mesh_bvh_finds_exactly_the_overlapping_box_pairs)
{
    enum { N = 700 };
    double *box = (double *)malloc(6 * N * sizeof(double));
    unsigned long long state = 12345;
    pair_list got = {0, 0}, want = {0, 0};
    svam__bvh bvh;
    svam_ctx ctx;
    test_alloc ta;
    size_t i, j, hits = 0, want_hits = 0;
    const double q[6] = {0.2, 0.2, 0.2, 0.5, 0.6, 0.4};
    for (i = 0; i < 6 * N; i += 6) {
        int k;
        for (k = 0; k < 3; k++) {
            double lo, w;
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            lo = (double)(state >> 11) / 9007199254740992.0;
            state = state * 6364136223846793005ull + 1442695040888963407ull;
            w = 0.05 * (double)(state >> 11) / 9007199254740992.0;
            /* a few exact touches: snapped to a grid of 1/64 */
            if (i % 36 == 0)
                lo = floor(lo * 64) / 64, w = 1.0 / 64;
            box[i + (size_t)k] = lo;
            box[i + 3 + (size_t)k] = lo + w;
        }
    }
    for (i = 0; i < N; i++) {
        for (j = i + 1; j < N; j++)
            if (overlap(box + 6 * i, box + 6 * j))
                collect_pair(&want, (uint32_t)i, (uint32_t)j);
        want_hits += (size_t)overlap(box + 6 * i, q);
    }
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam__bvh_build(&ctx, box, N, &bvh), SVAM_OK);
    CHECK_STATUS(svam__bvh_self_pairs(&ctx, &bvh, collect_pair, &got), SVAM_OK);
    CHECK(got.n == want.n && got.sum == want.sum);
    CHECK_STATUS(svam__bvh_query(&ctx, &bvh, q, count_hit, &hits), SVAM_OK);
    CHECK(hits == want_hits);
    /* two trees (here the same one twice): every ordered pair, self pairs included */
    hits = 0;
    CHECK_STATUS(svam__bvh_pairs(&ctx, &bvh, &bvh, count_pair, &hits), SVAM_OK);
    CHECK(hits == N + 2 * want.n);
    svam__bvh_free(&ctx, &bvh);
    CHECK_NO_LEAKS(&ta);
    free(box);
}

/* ---- allocation failures ---------------------------------------------------------- */

static void fill_everything(gen_mesh *g)
{
    const double c[3] = {0.5, 0.5, 0.5};
    uint32_t x;
    gen_init(g);
    gen_cube(g, -1, -1, -1, 3, 0);
    gen_cube(g, 0, 0, 0, 1, 0);       /* inside, facing out: not outward */
    gen_sphere(g, c, 0.7, 4, 5);      /* overlaps the inner cube */
    gen_cube_soup(g, 5, 0, 0, 1);     /* separate, split vertices */
    gen_triangle(g, 0, 0, 1);         /* degenerate */
    gen_triangle(g, 1, 2, 3);         /* stray */
    x = g->m.T[3 * 14 + 1], g->m.T[3 * 14 + 1] = g->m.T[3 * 14 + 2], g->m.T[3 * 14 + 2] = x;
}

TEST(mesh_diagnose_survives_every_allocation_failure)
{
    gen_mesh g;
    svam_mesh_report ref, r;
    long k;
    int reached_ok = 0;
    fill_everything(&g);
    ref = diagnose_ok(&g.m);
    CHECK(ref.self_intersections > 0 && ref.shells >= 4 && ref.degenerate_triangles == 1);
    for (k = 1; k < 10000 && !reached_ok; k++) {
        svam_ctx ctx;
        test_alloc ta;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_mesh_diagnose(&ctx, &g.m, NULL, &r);
        if (st == SVAM_OK) {
            reached_ok = 1;
            CHECK(memcmp(&r, &ref, sizeof r) == 0);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(r.struct_size == 0 && r.triangles == 0);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(reached_ok);
    gen_free(&g);
}

TEST(mesh_repair_survives_every_allocation_failure)
{
    gen_mesh g;
    svam_repair_options o;
    svam_repair_report ref;
    fill_everything(&g);
    svam_repair_options_init(&o);
    o.flags = SVAM_REPAIR_ALL | SVAM_REPAIR_WELD_NEAR;
    o.weld_tolerance = 1e-3;
    {
        svam_mesh out = repair_ok(&g.m, o.flags, o.weld_tolerance, 0, &ref);
        free_plain(&out);
    }
    repair_survives_allocation_failures(&g.m, &o, &ref, 10000);
    gen_free(&g);
}

/* ---- svam check ------------------------------------------------------------------- */

int svam_cli_check(int argc, char **argv);

static void write_mesh(const char *path, const svam_mesh *m)
{
    svam_ctx ctx;
    svam_ctx_init(&ctx);
    CHECK_MSG(svam_io_write_mesh(&ctx, path, m, SVAM_FORMAT_AUTO) == SVAM_OK, "%s", ctx.message);
}

/* Run `svam check ARGS`, stdout captured into out (NUL-terminated). Returns the status. */
static int run_check(char *out, size_t size, int argc, char **argv)
{
    char path[1024];
    int saved, fd, rc;
    ssize_t n;
    snprintf(path, sizeof path, "%s/check_stdout.txt", test_tmpdir());
    fflush(stdout);
    saved = dup(1);
    fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    close(fd);
    rc = svam_cli_check(argc, argv);
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
    fd = open(path, O_RDONLY);
    n = read(fd, out, size - 1);
    close(fd);
    out[n > 0 ? n : 0] = '\0';
    return rc;
}

TEST(check_command_exit_status_and_json_keys)
{
    static const char *keys[] = {"\"file\":", "\"triangles\":12", "\"vertices\":8",
                                 "\"boundary_edges\":0", "\"nonmanifold_edges\":0",
                                 "\"misoriented_edges\":0", "\"nonmanifold_vertices\":0",
                                 "\"degenerate_triangles\":0", "\"duplicate_triangles\":0",
                                 "\"self_intersections\":0", "\"shells\":1", "\"closed\":true",
                                 "\"oriented\":true", "\"outward\":true", "\"volume\":1,",
                                 "\"bbox\":[0,0,0,1,1,1]"};
    char cube[512], open_[512], flip[512], fixed[512], missing[512], out[8192];
    gen_mesh g;
    size_t i;
    uint32_t x;
    snprintf(cube, sizeof cube, "%s/check_cube.stl", test_tmpdir());
    snprintf(open_, sizeof open_, "%s/check_open.obj", test_tmpdir());
    snprintf(flip, sizeof flip, "%s/check_flip.stl", test_tmpdir());
    snprintf(fixed, sizeof fixed, "%s/check_fixed.stl", test_tmpdir());
    snprintf(missing, sizeof missing, "%s/check_missing.stl", test_tmpdir());
    gen_init(&g);
    gen_cube(&g, 0, 0, 0, 1, 0);
    write_mesh(cube, &g.m);
    g.m.nt = 10;
    write_mesh(open_, &g.m);
    g.m.nt = 12;
    x = g.m.T[3 * 5 + 1], g.m.T[3 * 5 + 1] = g.m.T[3 * 5 + 2], g.m.T[3 * 5 + 2] = x;
    write_mesh(flip, &g.m);
    gen_free(&g);
    {
        char *argv[] = {"check", "--json", cube, NULL};
        CHECK(run_check(out, sizeof out, 3, argv) == 0);
        for (i = 0; i < sizeof keys / sizeof keys[0]; i++)
            CHECK_MSG(strstr(out, keys[i]) != NULL, "%s missing in %s", keys[i], out);
        CHECK(out[0] == '{' && strchr(out, '\n') == out + strlen(out) - 1);
    }
    {
        char *argv[] = {"check", cube, open_, NULL};
        CHECK(run_check(out, sizeof out, 3, argv) == 1);
        CHECK_MSG(strstr(out, "4 boundary edges, the mesh is open") != NULL, "%s", out);
    }
    {
        char *argv[] = {"check", "--json", cube, missing, open_, NULL};
        CHECK(run_check(out, sizeof out, 5, argv) == 2);
        CHECK(strstr(out, "\"boundary_edges\":4") != NULL); /* the others are still checked */
        CHECK_MSG(strstr(out, "\"first\":{\"boundary_edge\":[1,3]}") != NULL, "%s", out);
    }
    {
        char *argv[] = {"check", "--bogus", cube, NULL};
        CHECK(run_check(out, sizeof out, 3, argv) == 2);
    }
    {
        char *argv[] = {"check", "--repair", "weld,nonsense", "-o", fixed, flip, NULL};
        CHECK(run_check(out, sizeof out, 6, argv) == 2);
    }
    {
        char *argv[] = {"check", "--repair", "weld=0.001,degenerate,duplicates,orient", "-o",
                        fixed, flip, NULL};
        CHECK(run_check(out, sizeof out, 6, argv) == 0);
        CHECK_MSG(strstr(out, "flipped 1 triangles") != NULL, "%s", out);
    }
    {
        char *argv[] = {"check", "--json", fixed, NULL};
        CHECK(run_check(out, sizeof out, 3, argv) == 0);
        CHECK(strstr(out, "\"solid\":true") != NULL);
    }
}

/* ---- independent oracle: admesh (Debian), when installed --------------------------- */

/* admesh's "Number of parts" and "Volume" of a file; 0 if admesh is not available */
static int admesh_parts_volume(const char *path, long *parts, double *volume)
{
    char cmd[1200], line[512];
    FILE *p;
    int found = 0;
    snprintf(cmd, sizeof cmd, "admesh -e -d -v '%s' 2>/dev/null", path);
    p = popen(cmd, "r");
    if (!p)
        return 0;
    while (fgets(line, sizeof line, p))
        if (sscanf(line, "Number of parts : %ld Volume : %lf", parts, volume) == 2)
            found = 1;
    pclose(p);
    return found;
}

TEST(mesh_shells_and_volume_agree_with_admesh)
{
    int which;
    if (system("admesh --version >/dev/null 2>&1") != 0) {
        fprintf(stderr, "admesh not installed: nothing to compare against\n");
        return;
    }
    for (which = 0; which < 4; which++) {
        gen_mesh g;
        svam_mesh_report r;
        char path[600];
        long parts = -1;
        double vol = 0;
        const double c[3] = {9, 0, 0};
        gen_init(&g);
        if (which == 0) {
            gen_cube(&g, 0, 0, 0, 3, 0);
            gen_cube(&g, 1, 1, 1, 1, 1);
            gen_cube(&g, 5, 0, 0, 1, 0);
        } else if (which == 1) {
            gen_sphere(&g, c, 2.0, 20, 30);
        } else if (which == 2) {
            gen_cube(&g, 0, 0, 0, 4, 0);
            gen_sphere(&g, c, 1.5, 12, 16);
            gen_box(&g, -5, 0, 0, -4, 7, 0.5);
        } else {
            gen_cube(&g, 0, 0, 0, 1, 0);
            gen_cube(&g, 1, 1, 1, 1, 0);
        }
        snprintf(path, sizeof path, "%s/admesh_%d.stl", test_tmpdir(), which);
        write_mesh(path, &g.m);
        r = diagnose_ok(&g.m);
        CHECK_MSG(admesh_parts_volume(path, &parts, &vol), "admesh output not understood");
        CHECK_MSG((size_t)parts == r.shells, "scene %d: admesh %ld parts, svam %zu shells",
                  which, parts, r.shells);
        /* admesh sums in single precision */
        CHECK_MSG(fabs(vol - r.volume) <= 1e-5 * fabs(r.volume), "scene %d: admesh %.9g, svam %.9g",
                  which, vol, r.volume);
        gen_free(&g);
    }
}

static const test_case cases[] = {
    T(mesh_cube_is_a_valid_solid_with_exact_volume),
    T(mesh_volume_is_exact_far_from_the_origin),
    T(mesh_volume_is_the_exactly_rounded_sum_despite_cancellation),
    T(mesh_volume_matches_integer_arithmetic_on_random_soups),
    T(mesh_open_cube_has_four_boundary_edges),
    T(mesh_require_solid_names_the_component_and_defect),
    T(mesh_flipped_face_has_three_misoriented_edges),
    T(mesh_cubes_sharing_an_edge_have_one_nonmanifold_edge),
    T(mesh_cubes_sharing_a_vertex_have_one_nonmanifold_vertex),
    T(mesh_triangle_through_a_cube_cuts_exactly_eight_side_triangles),
    T(mesh_prism_through_a_cube_gives_exactly_sixteen_pairs),
    T(mesh_overlapping_cubes_intersect_and_touching_ones_do_not),
    T(mesh_hollow_cube_with_reversed_inner_surface_is_outward),
    T(mesh_twenty_nested_shells_get_their_nesting_parity),
    T(mesh_inverted_cube_is_not_outward),
    T(mesh_degenerate_and_duplicate_triangles_are_counted),
    T(mesh_invalid_index_is_rejected_with_the_triangle_named),
    T(mesh_skipping_the_intersection_test_is_reported),
    T(mesh_counts_are_invariant_under_rotation_and_renumbering),
    T(mesh_empty_mesh_is_not_a_solid),
    T(mesh_diagnose_reports_progress_and_can_be_cancelled),
    T(mesh_moebius_strip_cannot_be_oriented),
    T(mesh_repair_orient_fixes_a_flipped_face),
    T(mesh_repair_outward_flips_inverted_shells_by_nesting),
    T(mesh_repair_weld_merges_split_vertices),
    T(mesh_repair_near_weld_links_chains_and_keeps_far_points),
    T(mesh_repair_drops_degenerate_duplicate_and_unused),
    T(mesh_repair_rejects_bad_tolerance),
    T(mesh_sphere_is_solid_and_overlapping_spheres_match_brute_force),
    T(mesh_intersections_match_brute_force_on_random_grid_triangles),
    T(mesh_bvh_finds_exactly_the_overlapping_box_pairs),
    T(mesh_diagnose_survives_every_allocation_failure),
    T(mesh_repair_survives_every_allocation_failure),
    T(check_command_exit_status_and_json_keys),
    T(mesh_shells_and_volume_agree_with_admesh),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
