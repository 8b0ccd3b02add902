/* tests/svam/test_pipeline.c — svam_generate end to end: the material solids are valid
 * solids, do not overlap each other or the components, conserve volume, have the fill
 * asked for; the pipeline is deterministic, reentrant, cancellable, leak-free and
 * refuses bad input with a message that names the defect. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "svam/svam.h"
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "scene.h"

/* Every property the issue asks of a result. */
static void check_result(svam_ctx *ctx, const scene *s, const svam_result *r, double fill,
                         double fill_tol)
{
    int k;
    size_t c;
    double vc = 0;
    for (k = 0; k < 2; k++) {
        svam_mesh_report mr;
        CHECK(r->material[k].nt > 0);
        CHECK_STATUS(svam_mesh_diagnose(ctx, &r->material[k], NULL, &mr), SVAM_OK);
        CHECK_MSG(svam_mesh_report_is_solid(&mr), "material %d: b%lu nm%lu mo%lu nmv%lu si%lu",
                  k + 1, (unsigned long)mr.boundary_edges, (unsigned long)mr.nonmanifold_edges,
                  (unsigned long)mr.misoriented_edges, (unsigned long)mr.nonmanifold_vertices,
                  (unsigned long)mr.self_intersections);
        CHECK(mr.volume > 0);
    }
    /* The materials do not overlap each other or any component and fill the outline:
     * at random points the winding numbers of material 1, material 2 and the components
     * add up to 1 inside the outline and to 0 outside (an oracle independent of the
     * Boolean that built them). */
    {
        double ob[6];
        uint64_t seed = 12345;
        int i, bad = 0;
        svam_mesh_bbox(&s->outline, ob);
        for (i = 0; i < 150; i++) {
            double p[3], w = 0, wo;
            int j;
            for (j = 0; j < 3; j++) {
                seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                p[j] = ob[j] + (ob[j + 3] - ob[j]) * (-0.05 + 1.1 * (double)(seed >> 11) / 9007199254740992.0);
            }
            wo = svam_mesh_winding_number(&s->outline, p);
            w = svam_mesh_winding_number(&r->material[0], p) + svam_mesh_winding_number(&r->material[1], p);
            for (c = 0; c < s->n; c++)
                w += wo > 0.5 ? svam_mesh_winding_number(s->in[c].mesh, p) : 0;
            if (fabs(w - (wo > 0.5 ? 1.0 : 0.0)) > 1e-6 && bad++ < 3)
                CHECK_MSG(0, "winding sum %.9f at (%g %g %g), outline %.3f", w, p[0], p[1], p[2], wo);
        }
        CHECK_MSG(bad == 0, "%d of 150 points covered wrongly", bad);
    }
    /* V1 + V2 + V(components ∩ outline) = V(outline) */
    for (c = 0; c < s->n; c++) {
        svam_csg_result x;
        CHECK_STATUS(svam_csg_boolean(ctx, s->in[c].mesh, &s->outline, SVAM_CSG_INTERSECTION,
                                      NULL, &x), SVAM_OK);
        vc += svam_mesh_volume(&x.mesh);
        svam_csg_result_free(ctx, &x);
    }
    CHECK_NEAR(svam_mesh_volume(&r->material[0]) + svam_mesh_volume(&r->material[1]) + vc,
               svam_mesh_volume(&s->outline), 1e-6);
    CHECK_MSG(fabs(r->report.fill_measured - fill) <= fill_tol, "fill %.4f wanted %.2f",
              r->report.fill_measured, fill);
    /* physics */
    CHECK(r->report.eps_o >= r->report.eps_e);
    CHECK(r->report.stretch >= 1.0);
    CHECK(r->report.t_max >= r->report.t_min && r->report.t_min > 0);
    CHECK(r->report.f_c > 0);
}

static void run_scene(scene *s, int layers, double fill, double fill_tol)
{
    svam_ctx ctx;
    svam_options o;
    svam_result r;
    svam_ctx_init(&ctx);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = layers;
    o.fill = fill;
    if (!CHECK_STATUS(svam_generate(&ctx, s->in, s->n, &s->outline, &o, &r), SVAM_OK)) {
        fprintf(stderr, "  %s\n", ctx.message);
        return;
    }
    check_result(&ctx, s, &r, fill, fill_tol);
    svam_result_free(&ctx, &r);
}

static void run_demo(int layers, double fill)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    run_scene(&s, layers, fill, 0.02);
    scene_free(&ctx, &s);
}

TEST(generate_demo_materials_are_valid_disjoint_solids_that_conserve_volume)
{
    run_demo(8, 0.5);
}

TEST(generate_fill_0_3_gives_material_1_fraction_0_3)
{
    run_demo(8, 0.3);
}

TEST(generate_components_rotated_at_arbitrary_angles)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 4, 3, 2, -6, 0, 0, 17.3, 41.9, 5.7);
    scene_add_box(&ctx, &s, 3, 3, 3, 6, 1, 0, -33.1, 12.2, 71.4);
    scene_add_box(&ctx, &s, 5, 2, 1, 0, 7, 1, 3.3, -8.8, 29.9);
    scene_outline(&ctx, &s, 26, 22, 12);
    run_scene(&s, 6, 0.5, 0.02);
    scene_free(&ctx, &s);
}

TEST(generate_component_touching_the_outline)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    /* The second box's top face lies in the outline's top face (z = 5). */
    scene_add_box(&ctx, &s, 4, 4, 2, -5, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 4, 4, 2, 5, 0, 4, 0, 0, 0);
    scene_outline(&ctx, &s, 24, 16, 10);
    run_scene(&s, 4, 0.5, 0.02);
    scene_free(&ctx, &s);
}

TEST(generate_twenty_components)
{
    svam_ctx ctx;
    scene s;
    int i, j;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    for (i = 0; i < 5; i++)
        for (j = 0; j < 4; j++)
            scene_add_box(&ctx, &s, 2, 1.5, 1, -12 + 6 * i, -9 + 6 * j, (i + j) % 2 ? 1 : -1,
                          0, 0, 15.0 * (i + j));
    scene_outline(&ctx, &s, 34, 28, 8);
    run_scene(&s, 4, 0.5, 0.02);
    scene_free(&ctx, &s);
}

static void meshes_equal(const svam_mesh *a, const svam_mesh *b)
{
    CHECK(a->nv == b->nv && a->nt == b->nt);
    if (a->nv == b->nv && a->nt == b->nt) {
        CHECK(memcmp(a->V, b->V, a->nv * 3 * sizeof(double)) == 0);
        CHECK(memcmp(a->T, b->T, a->nt * 3 * sizeof(uint32_t)) == 0);
    }
}

typedef struct thread_job {
    scene *s;
    svam_result r;
    svam_status st;
} thread_job;

static void *generate_thread(void *arg)
{
    thread_job *j = (thread_job *)arg;
    svam_ctx ctx;
    svam_options o;
    svam_ctx_init(&ctx);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 4;
    o.check_outputs = 0;
    j->st = svam_generate(&ctx, j->s->in, j->s->n, &j->s->outline, &o, &j->r);
    return NULL;
}

TEST(generate_is_deterministic_and_reentrant_across_threads)
{
    svam_ctx ctx;
    scene s;
    thread_job a, b, c;
    pthread_t ta, tb;
    int k;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, -4, 0, 0, 10, 20, 30);
    scene_add_box(&ctx, &s, 2, 2, 2, 4, 0, 0, 0, 0, 0);
    scene_outline(&ctx, &s, 18, 10, 8);
    memset(&a, 0, sizeof a), memset(&b, 0, sizeof b), memset(&c, 0, sizeof c);
    a.s = b.s = c.s = &s;
    generate_thread(&c); /* alone */
#if defined(__SANITIZE_ADDRESS__)
    /* One thread at a time under ASan: the sanitizer allocator of this toolchain (GCC 12)
     * takes no lock around fork, so a TetGen child forked while the other thread is
     * inside malloc can inherit a held allocator lock and wait forever (seen once in CI).
     * glibc's malloc is fork-safe, so the other builds run the two threads at once. */
    pthread_create(&ta, NULL, generate_thread, &a);
    pthread_join(ta, NULL);
    pthread_create(&tb, NULL, generate_thread, &b);
    pthread_join(tb, NULL);
#else
    pthread_create(&ta, NULL, generate_thread, &a);
    pthread_create(&tb, NULL, generate_thread, &b);
    pthread_join(ta, NULL);
    pthread_join(tb, NULL);
#endif
    CHECK_STATUS(a.st, SVAM_OK);
    CHECK_STATUS(b.st, SVAM_OK);
    CHECK_STATUS(c.st, SVAM_OK);
    for (k = 0; k < 2; k++) {
        meshes_equal(&a.r.material[k], &c.r.material[k]);
        meshes_equal(&b.r.material[k], &c.r.material[k]);
    }
    svam_result_free(&ctx, &a.r);
    svam_result_free(&ctx, &b.r);
    svam_result_free(&ctx, &c.r);
    scene_free(&ctx, &s);
}

typedef struct cancel_at {
    int calls, cancel_on;
} cancel_at;

static int cancel_cb(void *user, const char *stage, double fraction)
{
    cancel_at *c = (cancel_at *)user;
    (void)stage, (void)fraction;
    return ++c->calls == c->cancel_on;
}

TEST(generate_cancelled_at_every_progress_call_frees_everything)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_options o;
    svam_result r;
    cancel_at ca;
    svam_status st;
    int total, k;
    test_ctx_init(&ctx, &ta);
    two_box_scene(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 2;
    o.check_outputs = 0;
    o.spacing = 1.0;
    /* Count the progress calls of a full run, then cancel at each one in turn. */
    memset(&ca, 0, sizeof ca);
    ctx.progress = cancel_cb;
    ctx.progress_user = &ca;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
    svam_result_free(&ctx, &r);
    total = ca.calls;
    CHECK(total >= 6);
    for (k = 1; k <= total; k += (total > 40 ? total / 40 : 1)) {
        long live_before = ta.live_blocks;
        ca.calls = 0;
        ca.cancel_on = k;
        st = svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r);
        if (st == SVAM_OK) {
            /* TetGen's stage polls for cancellation by the clock, so a loaded machine
             * makes more calls in the counting run: then call k may not come at all */
            CHECK_MSG(ca.calls < k, "call %d of %d asked to cancel, but the run succeeded",
                      k, ca.calls);
            svam_result_free(&ctx, &r);
            continue;
        }
        CHECK_STATUS(st, SVAM_E_CANCELLED);
        CHECK(r.material[0].nt == 0 && r.material[1].nt == 0 && r.u == NULL);
        CHECK_MSG(ta.live_blocks == live_before, "cancel at call %d leaked %ld blocks", k,
                  ta.live_blocks - live_before);
    }
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
}

TEST(generate_refuses_bad_options_with_a_message)
{
    svam_ctx ctx;
    scene s;
    svam_options o;
    svam_result r;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, -4, 0, 0, 0, 0, 0);
    scene_outline(&ctx, &s, 18, 10, 8);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 0;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "layers") != NULL);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 10000;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.fill = NAN;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "fill") != NULL);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.eps1 = -1;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "permittivit") != NULL);
    scene_free(&ctx, &s);
}

TEST(generate_refuses_an_open_component_naming_it)
{
    svam_ctx ctx;
    scene s;
    svam_result r;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, -4, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 2, 2, 2, 4, 0, 0, 0, 0, 0);
    s.in[1].name = "relay.stl";
    s.parts[1].nt -= 2; /* drop a face: 4 boundary edges */
    scene_outline(&ctx, &s, 18, 10, 8);
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, NULL, &r), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "component 2 (relay.stl)") != NULL);
    CHECK(strstr(ctx.message, "boundary edges") != NULL);
    s.parts[1].nt += 2;
    scene_free(&ctx, &s);
}

TEST(generate_refuses_overlapping_components_naming_both)
{
    svam_ctx ctx;
    scene s;
    svam_result r;
    svam_status st;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, -1, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 2, 2, 2, 0.5, 0, 0, 0, 0, 0);
    scene_outline(&ctx, &s, 18, 10, 8);
    st = svam_generate(&ctx, s.in, s.n, &s.outline, NULL, &r);
    CHECK_STATUS(st, SVAM_E_GEOMETRY);
    CHECK_MSG(strstr(ctx.message, "components 1 (box) and 2 (box) overlap or touch") != NULL,
              "message: %s", ctx.message);
    scene_free(&ctx, &s);
}

TEST(generate_refuses_a_component_outside_the_outline)
{
    svam_ctx ctx;
    scene s;
    svam_result r;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, -4, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 2, 2, 2, 40, 0, 0, 0, 0, 0);
    scene_outline(&ctx, &s, 18, 10, 8);
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, NULL, &r), SVAM_E_GEOMETRY);
    CHECK(strstr(ctx.message, "component 2") && strstr(ctx.message, "outside the outline"));
    scene_free(&ctx, &s);
}

/* The report of a real run with f = 0.3, ε1 = 10, ε2 = 2.5, worked out by hand:
 *   ε_o = 0.3·10 + 0.7·2.5 = 4.75
 *   1/ε_e = 0.3/10 + 0.7/2.5 = 0.31, ε_e = 3.2258064516129...
 *   a = √(ε_o/ε_e) = √(4.75·0.31) = √1.4725 = 1.21346610995116
 *   ε = √(ε_o ε_e) = √(4.75/0.31) = 3.91440680629406
 *   f_c = c0 / (4 t_p95 √10), c0 = 299792458 m/s = 2.99792458e11 mm/s (t_p95: the larger
 *   95th percentile of the two materials' thicknesses)
 * f ≠ 1/2 so that swapping f and 1 − f (ε_o would be 7.75) cannot pass. */
TEST(report_json_states_the_physics)
{
    svam_ctx ctx;
    scene s;
    svam_options o;
    svam_result r;
    svam_status st;
    char *json = NULL;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 4;
    o.fill = 0.3;
    o.spacing = 0.5;
    o.check_outputs = 0;
    st = svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r);
    CHECK_MSG(st == SVAM_OK, "%s: %s", svam_status_name(st), ctx.message);
    if (st == SVAM_OK) {
        const svam_report *rep = &r.report;
        CHECK_NEAR(rep->eps_o, 4.75, 1e-14);
        CHECK_NEAR(rep->eps_e, 3.2258064516129032, 1e-14);
        CHECK_NEAR(rep->stretch, 1.2134661099511597, 1e-14);
        CHECK_NEAR(rep->eps_transform, 3.9144068062940636, 1e-14);
        CHECK(rep->t_p95 > 0 && rep->t_p95 <= rep->t_max && rep->t_max < 18);
        CHECK_NEAR(rep->f_c * 4.0 * rep->t_p95 * 3.1622776601683795, 2.99792458e11, 1e-12);
        CHECK_STATUS(svam_report_json(&ctx, rep, &o, NULL, 0, &json), SVAM_OK);
        CHECK(json && strstr(json, "\"eps_o\": 4.75") != NULL);
        CHECK(json && strstr(json, "\"eps_e\": 3.225806452") != NULL);
        CHECK(json && strstr(json, "\"stretch\": 1.21346611") != NULL);
        CHECK(json && strstr(json, "\"layers\": 4") != NULL);
        CHECK(json && strstr(json, "\"fill\": 0.3") != NULL);
        svam_free(&ctx, json);
    }
    svam_result_free(&ctx, &r);
    scene_free(&ctx, &s);
}

/* Fail allocation k of a run of generate on the two-box scene, for k = 1, 1 + step, ...
 * (every k for step 1): each run returns SVAM_E_NOMEM (or succeeds, where the failed
 * allocation had a fallback) with an empty result and nothing leaked. Returns the
 * number of failed runs. */
static long sweep_allocation_failures(const svam_options *o, long dense, long spread)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_result r;
    long total, k, step, failures = 0;
    test_ctx_init(&ctx, &ta);
    two_box_scene(&ctx, &s);
    {
        long before = ta.total_allocs;
        CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, o, &r), SVAM_OK);
        svam_result_free(&ctx, &r);
        total = ta.total_allocs - before;
    }
    CHECK(total > 100);
    /* every one of the first `dense` allocations, then about `spread` over the rest */
    step = spread > 0 && total > dense + spread ? (total - dense) / spread : 1;
    for (k = 1; k <= total; k += (k < dense ? 1 : step)) {
        long live_before = ta.live_blocks;
        svam_status st;
        ta.fail_at = ta.total_allocs + k;
        st = svam_generate(&ctx, s.in, s.n, &s.outline, o, &r);
        ta.fail_at = 0;
        if (st == SVAM_OK) { /* the failed allocation had a fallback */
            svam_result_free(&ctx, &r);
            continue;
        }
        failures++;
        if (!CHECK_MSG(st == SVAM_E_NOMEM, "allocation %ld: %s (%s)", k,
                       svam_status_name(st), ctx.message))
            break;
        CHECK(r.material[0].nt == 0 && r.u == NULL);
        if (!CHECK_MSG(ta.live_blocks == live_before, "allocation %ld: %ld blocks leaked", k,
                       ta.live_blocks - live_before))
            break;
    }
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
    return failures;
}

TEST(generate_allocation_failures_return_nomem_and_leak_nothing)
{
    svam_options o;
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 2;
    o.check_outputs = 0;
    o.spacing = 1.0;
    CHECK(sweep_allocation_failures(&o, 120, 120) > 60);
}

/* Every allocation of a whole run (a coarse mesh of the two-box scene: ~1700 of them,
 * with the float rounding and the final check), one at a time. Sanitizer builds, ~5x
 * slower, take every 7th. */
TEST(generate_every_allocation_failure_returns_nomem_and_leaks_nothing)
{
    svam_options o;
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 2;
    o.spacing = 2.0;
    o.mesh_size = 6.0;
#if defined(__SANITIZE_ADDRESS__)
    CHECK(sweep_allocation_failures(&o, 0, 240) > 100);
#else
    CHECK(sweep_allocation_failures(&o, 1L << 30, 0) > 1000);
#endif
}

/* The mesh adaptation's own allocations (estimate, refinement points, the next PLC):
 * about 300 failures spread over a run that meshes at least twice. */
TEST(generate_allocation_failures_while_adapting_the_mesh_return_nomem_and_leak_nothing)
{
    svam_ctx ctx;
    scene s;
    svam_result r;
    svam_options o;
    svam_options_init(&o);
    o.layers = 2;
    o.spacing = 2.0;
    o.mesh_size = 6.0;
    o.tolerance = 2.0; /* four meshings of ~4k tets: 0.2 s a run */
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
    CHECK_MSG(r.report.mesh_passes >= 2, "%d meshings: the sweep would not adapt",
              r.report.mesh_passes);
    svam_result_free(&ctx, &r);
    scene_free(&ctx, &s);
#if defined(__SANITIZE_ADDRESS__)
    CHECK(sweep_allocation_failures(&o, 0, 60) > 30);
#else
    CHECK(sweep_allocation_failures(&o, 0, 300) > 100);
#endif
}

TEST(generate_single_component_and_tiny_scale_scenes)
{
    svam_ctx ctx;
    scene s;
    svam_ctx_init(&ctx);
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3, 2, 2, 0, 0, 0, 10, 20, 30);
    scene_outline(&ctx, &s, 10, 8, 6);
    run_scene(&s, 4, 0.5, 0.02);
    scene_free(&ctx, &s);
    /* the same two-part circuit at the micrometre scale (mm units x 1e-3) */
    memset(&s, 0, sizeof s);
    scene_add_box(&ctx, &s, 3e-3, 2e-3, 2e-3, -4e-3, 0, 0, 0, 0, 0);
    scene_add_box(&ctx, &s, 2e-3, 2e-3, 2e-3, 4e-3, 0, 0, 0, 0, 0);
    scene_outline(&ctx, &s, 18e-3, 10e-3, 8e-3);
    run_scene(&s, 4, 0.5, 0.02);
    scene_free(&ctx, &s);
}

/* ---- user limits (max_seconds, max_memory_mb) --------------------------------------- */

typedef struct stage_log {
    int saw_tetgen, calls;
} stage_log;

static int log_stages(void *user, const char *stage, double fraction)
{
    stage_log *l = (stage_log *)user;
    (void)fraction;
    l->calls++;
    l->saw_tetgen |= strcmp(stage, "tetgen") == 0;
    return 0;
}

/* Two boxes (layers 2) under the options o: SVAM_E_LIMIT with a message starting with
 * prefix and holding both words, an empty result, nothing leaked, the caller's callback
 * back in place; *sl logs what the callback saw. */
static void check_limit(const svam_options *o, const char *prefix, const char *word1,
                        const char *word2, stage_log *sl)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_result r;
    test_ctx_init(&ctx, &ta);
    two_box_scene(&ctx, &s);
    memset(sl, 0, sizeof *sl);
    ctx.progress = log_stages, ctx.progress_user = sl;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, o, &r), SVAM_E_LIMIT);
    CHECK_MSG(strncmp(ctx.message, prefix, strlen(prefix)) == 0, "message: %s", ctx.message);
    CHECK_MSG(strstr(ctx.message, word1) && strstr(ctx.message, word2), "message: %s",
              ctx.message);
    CHECK(r.material[0].nt == 0 && r.material[1].nt == 0 && r.tets.nt == 0 && r.u == NULL);
    CHECK(ctx.progress == log_stages && ctx.progress_user == sl);
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
}

/* check_limit with a memory budget of mb MiB; returns whether TetGen ran. */
static int check_memory_limit(double spacing, double mesh_size, size_t mb, const char *word1,
                              const char *word2)
{
    svam_options o;
    stage_log sl;
    char prefix[80];
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 2, o.spacing = spacing, o.mesh_size = mesh_size, o.max_memory_mb = mb;
    snprintf(prefix, sizeof prefix, "memory limit (max_memory_mb) of %lu MiB", (unsigned long)mb);
    check_limit(&o, prefix, word1, word2, &sl);
    return sl.saw_tetgen;
}

TEST(generate_tiny_memory_limit_stops_before_the_cells_naming_the_sites)
{
    /* spacing 0.1 samples the two boxes' 56 mm^2 with thousands of sites: 1 MiB holds 682 */
    CHECK(!check_memory_limit(0.1, 0, 1, "sites", "limit 682"));
}

TEST(generate_memory_limit_refuses_a_tet_mesh_too_fine_before_tetgen)
{
    /* mesh size 0.3: tets of at most 0.2036 mm^3 in a 40 mm box, at least 314k of them */
    CHECK(!check_memory_limit(1.0, 0.3, 50, "at least 314", "tets"));
}

TEST(generate_memory_limit_holds_tetgen_to_the_tets_it_allows)
{
    /* 6 MiB allow 19660 tets; the default mesh of this scene has about 32k */
    CHECK(check_memory_limit(1.0, 0, 6, "at most 19660 tets fit", "TetGen"));
}

TEST(generate_tiny_time_limit_stops_at_the_first_progress_point)
{
    svam_options o;
    stage_log sl;
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 2, o.spacing = 1.0, o.max_seconds = 1e-9;
    check_limit(&o, "time limit (max_seconds) of 1e-09 s reached during ", ", after ", " s", &sl);
    CHECK(sl.calls == 0); /* the deadline is checked before the caller is told */
}

TEST(generate_limits_not_reached_change_nothing)
{
    svam_ctx ctx;
    scene s;
    svam_options o;
    svam_result a, b;
    int k;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.layers = 2, o.spacing = 1.0, o.check_outputs = 0;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &a), SVAM_OK);
    CHECK_STATUS(svam_options_set(&o, "max_seconds", 3600), SVAM_OK);
    CHECK_STATUS(svam_options_set(&o, "max_memory_mb", 4096), SVAM_OK);
    CHECK(o.max_seconds == 3600 && o.max_memory_mb == 4096);
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &b), SVAM_OK);
    for (k = 0; k < 2; k++)
        meshes_equal(&a.material[k], &b.material[k]);
    svam_result_free(&ctx, &a);
    svam_result_free(&ctx, &b);
    scene_free(&ctx, &s);
}

TEST(generate_refuses_bad_limits_with_a_message)
{
    svam_ctx ctx;
    scene s;
    svam_options o;
    svam_result r;
    svam_ctx_init(&ctx);
    two_box_scene(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.max_seconds = NAN;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "max_seconds") != NULL);
    o.max_seconds = -1;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    CHECK_STATUS(svam_options_set(&o, "max_memory_mb", 2e12), SVAM_OK); /* above 2^40 */
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "max_memory_mb") != NULL);
    scene_free(&ctx, &s);
}

static const test_case cases[] = {
    T(generate_demo_materials_are_valid_disjoint_solids_that_conserve_volume),
    T(generate_fill_0_3_gives_material_1_fraction_0_3),
    T(generate_components_rotated_at_arbitrary_angles),
    T(generate_component_touching_the_outline),
    T(generate_twenty_components),
    T(generate_is_deterministic_and_reentrant_across_threads),
    T(generate_cancelled_at_every_progress_call_frees_everything),
    T(generate_refuses_bad_options_with_a_message),
    T(generate_refuses_an_open_component_naming_it),
    T(generate_refuses_overlapping_components_naming_both),
    T(generate_refuses_a_component_outside_the_outline),
    T(report_json_states_the_physics),
    T(generate_allocation_failures_return_nomem_and_leak_nothing),
    T(generate_every_allocation_failure_returns_nomem_and_leaks_nothing),
    T(generate_allocation_failures_while_adapting_the_mesh_return_nomem_and_leak_nothing),
    T(generate_single_component_and_tiny_scale_scenes),
    T(generate_tiny_memory_limit_stops_before_the_cells_naming_the_sites),
    T(generate_memory_limit_refuses_a_tet_mesh_too_fine_before_tetgen),
    T(generate_memory_limit_holds_tetgen_to_the_tets_it_allows),
    T(generate_tiny_time_limit_stops_at_the_first_progress_point),
    T(generate_limits_not_reached_change_nothing),
    T(generate_refuses_bad_limits_with_a_message),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
