/* tests/svam/test_hostile.c — svam_generate on hostile geometry: each input gets a precise
 * status and a message naming the part and the defect, or, where the input is
 * legitimately fine (coordinates of 1e-9 mm or 1e9 mm scale), valid solids. Every case
 * leaks nothing and leaves the result empty on failure. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "scene.h"
#include "svam/mesh.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Run generate on s with small settings; check status and that the message holds each
 * of the (up to three) words. On failure the result must be empty. */
static void expect(scene *s, svam_status want, const char *w1, const char *w2, const char *w3)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_options o;
    svam_result r;
    svam_status st;
    test_ctx_init(&ctx, &ta);
    svam_options_init(&o);
    o.layers = 2, o.spacing = 1.0;
    o.tolerance = 0; /* one mesh: these scenes test refusals and scale, not convergence */
    st = svam_generate(&ctx, s->in, s->n, s->outline.nt ? &s->outline : NULL, &o, &r);
    CHECK_MSG(st == want, "status %s, wanted %s (%s)", svam_status_name(st),
              svam_status_name(want), ctx.message);
    if (st == SVAM_OK) {
        svam_result_free(&ctx, &r);
    } else {
        CHECK(r.material[0].nt == 0 && r.material[1].nt == 0 && r.u == NULL);
        CHECK_MSG((!w1 || strstr(ctx.message, w1)) && (!w2 || strstr(ctx.message, w2)) &&
                      (!w3 || strstr(ctx.message, w3)),
                  "message \"%s\" lacks \"%s\" / \"%s\" / \"%s\"", ctx.message, w1 ? w1 : "",
                  w2 ? w2 : "", w3 ? w3 : "");
    }
    CHECK_NO_LEAKS(&ta);
}

/* Component k of s gets the triangles of a second box appended: a closed, manifold mesh
 * whose two shells cross (a self-intersecting component). */
static void merge_overlapping_box(svam_ctx *ctx, scene *s, size_t k, double dx)
{
    svam_mesh other, *m = &s->parts[k];
    double size[3] = {2, 2, 2}, b[6];
    svam_placement p;
    size_t i;
    memset(&p, 0, sizeof p);
    svam_mesh_bbox(m, b);
    p.translate[0] = 0.5 * (b[0] + b[3]) + dx;
    p.translate[1] = 0.5 * (b[1] + b[4]) + 0.3;
    p.translate[2] = 0.5 * (b[2] + b[5]) + 0.2;
    CHECK_STATUS(svam_shape_box(ctx, size, &p, &other), SVAM_OK);
    /* ctx uses the default allocator (malloc/realloc/free) */
    m->V = (double *)realloc(m->V, 3 * (m->nv + other.nv) * sizeof(double));
    m->T = (uint32_t *)realloc(m->T, 3 * (m->nt + other.nt) * sizeof(uint32_t));
    memcpy(m->V + 3 * m->nv, other.V, 3 * other.nv * sizeof(double));
    for (i = 0; i < 3 * other.nt; i++)
        m->T[3 * m->nt + i] = other.T[i] + (uint32_t)m->nv;
    m->nv += other.nv, m->nt += other.nt;
    svam_mesh_free(ctx, &other);
}

TEST(hostile_self_intersecting_component_is_named)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    s.in[1].name = "relay.stl";
    merge_overlapping_box(&ctx, &s, 1, 0.5);
    expect(&s, SVAM_E_BAD_MESH, "component 2 (relay.stl)", "self-intersecting", NULL);
    scene_free(&ctx, &s);
}

TEST(hostile_components_touching_along_a_face_are_named)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 2, 2, 2, -1, 0, 0, 0, 0, 0); /* x in [-2, 0] */
    scene_add_box(&ctx, &s, 2, 2, 2, 1, 0, 0, 0, 0, 0);  /* x in [0, 2]: a shared face */
    scene_outline(&ctx, &s, 12, 8, 8);
    expect(&s, SVAM_E_GEOMETRY, "1", "2", NULL);
    scene_free(&ctx, &s);
}

TEST(hostile_identical_components_are_refused_as_overlapping)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 2, 2, 2, 0, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 2, 2, 2, 0, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 2, 2, 2, 0, 0, 0, 0, 0, 0);
    scene_outline(&ctx, &s, 12, 8, 8);
    expect(&s, SVAM_E_GEOMETRY, "components ", "overlap or touch", NULL);
    scene_free(&ctx, &s);
}

TEST(hostile_zero_volume_component_is_named)
{
    svam_ctx ctx;
    scene s;
    size_t i;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    for (i = 0; i < s.parts[0].nv; i++) /* flatten the first box onto z = 0: its top and */
        s.parts[0].V[3 * i + 2] = 0;    /* bottom faces now share their edges */
    expect(&s, SVAM_E_BAD_MESH, "component 1 (box)", "non-manifold edge", NULL);
    scene_free(&ctx, &s);
}

TEST(hostile_open_outline_is_named)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    s.outline.nt--; /* drop the last triangle */
    expect(&s, SVAM_E_BAD_MESH, "outline", "boundary edges", NULL);
    s.outline.nt++;
    scene_free(&ctx, &s);
}

TEST(hostile_inverted_outline_is_named)
{
    svam_ctx ctx;
    scene s;
    size_t t;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    for (t = 0; t < s.outline.nt; t++) {
        uint32_t x = s.outline.T[3 * t + 1];
        s.outline.T[3 * t + 1] = s.outline.T[3 * t + 2];
        s.outline.T[3 * t + 2] = x;
    }
    expect(&s, SVAM_E_BAD_MESH, "outline", "inside out", NULL);
    scene_free(&ctx, &s);
}

/* The outline inside a component: nothing is left to fill. */
TEST(hostile_outline_smaller_than_a_component_is_named)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 30, 20, 20, 0, 0, 0, 0, 0, 0); /* holds the whole outline */
    scene_outline(&ctx, &s, 14, 8, 8);
    expect(&s, SVAM_E_GEOMETRY, "component 1", "outline", NULL);
    scene_free(&ctx, &s);
}

/* A component sticking out of the outline (a connector through the board's edge) is
 * legitimate: the materials fill the outline around it. */
TEST(hostile_component_sticking_out_of_the_outline_is_fine)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, -3, -2, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 20, 2, 2, 3, 2, 0, 0, 0, 0); /* x in [-7, 13], outline [-7, 7] */
    scene_outline(&ctx, &s, 14, 8, 8);
    expect(&s, SVAM_OK, NULL, NULL, NULL);
    scene_free(&ctx, &s);
}

/* The two-box scene scaled by k: legitimately fine at any scale the doubles hold, so the
 * result must be valid solids that fill the outline. */
static void scaled_scene_is_valid(double k)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_options o;
    svam_result r;
    size_t i;
    int m;
    test_ctx_init(&ctx, &ta);
    two_box_scene(&ctx, &s);
    for (i = 0; i < s.n; i++)
        for (m = 0; m < (int)(3 * s.parts[i].nv); m++)
            s.parts[i].V[m] *= k;
    for (m = 0; m < (int)(3 * s.outline.nv); m++)
        s.outline.V[m] *= k;
    svam_options_init(&o);
    o.layers = 2;
    o.spacing = 1.0 * k;
    o.tolerance = 0; /* one mesh: an absolute tolerance means nothing across scales */
    if (CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK)) {
        double vol = 0;
        for (m = 0; m < 2; m++) {
            svam_mesh_report rep;
            CHECK_STATUS(svam_mesh_diagnose(&ctx, &r.material[m], NULL, &rep), SVAM_OK);
            CHECK_MSG(svam_mesh_report_is_solid(&rep), "scale %g: material %d is not a solid",
                      k, m + 1);
            vol += rep.volume;
        }
        /* outline 18×10×8 minus the boxes 3×2×2 and 2×2×2, all times k³ */
        CHECK_NEAR(vol / (k * k * k), 1440.0 - 12.0 - 8.0, 1e-6 * 1440.0);
        svam_result_free(&ctx, &r);
    } else {
        fprintf(stderr, "  scale %g: %s\n", k, ctx.message);
    }
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
}

TEST(hostile_scene_of_1e_minus_9_mm_gives_valid_solids)
{
    scaled_scene_is_valid(1e-9); /* the boxes are 2e-9 mm across */
}

TEST(hostile_scene_of_1e9_mm_gives_valid_solids)
{
    scaled_scene_is_valid(1e9 / 18.0); /* the outline is 1e9 mm across */
}

static const test_case cases[] = {
    T(hostile_self_intersecting_component_is_named),
    T(hostile_components_touching_along_a_face_are_named),
    T(hostile_identical_components_are_refused_as_overlapping),
    T(hostile_zero_volume_component_is_named),
    T(hostile_open_outline_is_named),
    T(hostile_inverted_outline_is_named),
    T(hostile_outline_smaller_than_a_component_is_named),
    T(hostile_component_sticking_out_of_the_outline_is_fine),
    T(hostile_scene_of_1e_minus_9_mm_gives_valid_solids),
    T(hostile_scene_of_1e9_mm_gives_valid_solids),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
