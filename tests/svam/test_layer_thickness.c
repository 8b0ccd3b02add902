/* tests/svam/test_layer_thickness.c — the report's layer thickness agrees with the layers
 * measured on the output meshes alone (shortest chords across the material solids at
 * random points, chord_thickness.h), and the layers hold what the options ask: equal
 * layers by default, the design frequency's quarter wave, the printable wall.
 * `test_layer_thickness measure OUTDIR` prints the chord figures of a generated output
 * directory next to its report (for scenes run by hand). */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "svam/svam.h"
#include "svam/io.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "chord_thickness.h"
#include "scene.h"

static int within(double reported, double measured, double rel)
{
    return fabs(reported - measured) <= rel * measured;
}

/* The report's p5, p50 and p95 of each material within 20% of the chord measurement. */
static void check_report_matches_chords(const svam_result *r, const scene *s, int npoints)
{
    double ob[6];
    chord_stats cs[2];
    int k;
    svam_mesh_bbox(&s->outline, ob);
    CHECK(chord_measure(r->material, ob, npoints, cs));
    for (k = 0; k < 2; k++) {
        const svam_layers_thickness *t = &r->report.layer_thickness[k];
        fprintf(stderr, "material %d: report p5 %.3f p50 %.3f p95 %.3f | chords p5 %.3f p50 "
                "%.3f p95 %.3f (%lu points)\n", k + 1, t->p5, t->p50, t->p95, cs[k].p5,
                cs[k].p50, cs[k].p95, (unsigned long)cs[k].samples);
        CHECK(cs[k].samples > 100);
        CHECK_MSG(within(t->p5, cs[k].p5, 0.2), "material %d p5: report %g, chords %g", k + 1,
                  t->p5, cs[k].p5);
        CHECK_MSG(within(t->p50, cs[k].p50, 0.2), "material %d p50: report %g, chords %g",
                  k + 1, t->p50, cs[k].p50);
        CHECK_MSG(within(t->p95, cs[k].p95, 0.2), "material %d p95: report %g, chords %g",
                  k + 1, t->p95, cs[k].p95);
    }
}

/* Physically possible figures: positive, finite, no layer thicker than the outline. */
static void check_figures_possible(const svam_result *r, const scene *s)
{
    double ob[6], diag;
    int k;
    svam_mesh_bbox(&s->outline, ob);
    diag = sqrt((ob[3] - ob[0]) * (ob[3] - ob[0]) + (ob[4] - ob[1]) * (ob[4] - ob[1]) +
                (ob[5] - ob[2]) * (ob[5] - ob[2]));
    for (k = 0; k < 2; k++) {
        const svam_layers_thickness *t = &r->report.layer_thickness[k];
        CHECK(t->samples > 0);
        CHECK(t->p1 > 0 && t->p1 <= t->p5 && t->p5 <= t->p50 && t->p50 <= t->p95 &&
              t->p95 <= t->max);
        CHECK_MSG(t->max <= diag, "material %d: thickest %g > outline diagonal %g", k + 1,
                  t->max, diag);
    }
    CHECK(isfinite(r->report.f_c) && r->report.f_c > 0);
}

TEST(report_layer_thickness_matches_chords_on_the_output_meshes)
{
    svam_ctx ctx;
    svam_options o;
    svam_result r;
    scene s;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
    check_figures_possible(&r, &s);
    check_report_matches_chords(&r, &s, 4000);
    svam_result_free(&ctx, &r);
    scene_free(&ctx, &s);
}

static double chord_spread(const svam_result *r, const scene *s)
{
    double ob[6];
    chord_stats cs[2];
    svam_mesh_bbox(&s->outline, ob);
    CHECK(chord_measure(r->material, ob, 3000, cs));
    return (cs[0].p95 > cs[1].p95 ? cs[0].p95 : cs[1].p95) /
           (cs[0].p5 < cs[1].p5 ? cs[0].p5 : cs[1].p5);
}

/* Equal layers (the default) narrow the spread p95/p5 of the thickness measured on the
 * meshes to well under half of what the levels u = k/N give (demo: 10.9 against 31.8). */
TEST(equal_levels_narrow_the_thickness_spread_measured_on_the_meshes)
{
    svam_ctx ctx;
    svam_options o;
    svam_result r;
    scene s;
    double equal, field;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
    equal = chord_spread(&r, &s);
    svam_result_free(&ctx, &r);
    o.level_rule = SVAM_LEVELS_FIELD;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
    field = chord_spread(&r, &s);
    CHECK(r.report.fill_measured > 0.48 && r.report.fill_measured < 0.52);
    svam_result_free(&ctx, &r);
    fprintf(stderr, "spread p95/p5: equal %.3g, field %.3g\n", equal, field);
    CHECK_MSG(equal < 0.5 * field, "equal layers: spread %g, field rule %g", equal, field);
    scene_free(&ctx, &s);
}

/* Both materials' p95, measured on the meshes, at most quarter. */
static void check_chords_hold(const svam_result *r, const scene *s, double quarter)
{
    double ob[6];
    chord_stats cs[2];
    int k;
    svam_mesh_bbox(&s->outline, ob);
    CHECK(chord_measure(r->material, ob, 3000, cs));
    for (k = 0; k < 2; k++)
        CHECK_MSG(cs[k].p95 <= quarter, "material %d (%d layers): measured p95 %g > %g",
                  k + 1, r->report.layers_used, cs[k].p95, quarter);
}

/* --frequency without --layers: either the output's layers, measured on the meshes, hold
 * the quarter wave c0/(4 f sqrt(eps_max)) at p95, or the run stops naming both numbers. */
TEST(design_frequency_5ghz_holds_the_quarter_wave_or_names_the_min_wall)
{
    svam_ctx ctx;
    svam_options o;
    svam_result r;
    scene s;
    svam_status st;
    double quarter = 299792458e3 / (4 * 5e9 * sqrt(10.0));
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.design_frequency = 5e9;
    o.layers = 0;
    st = svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r);
    if (st == SVAM_OK) {
        check_chords_hold(&r, &s, quarter);
        CHECK(r.report.layers_used >= 1);
        svam_result_free(&ctx, &r);
    } else {
        CHECK_STATUS(st, SVAM_E_GEOMETRY);
        CHECK_MSG(strstr(ctx.message, "5 GHz needs layers <= 4.74 mm") &&
                  strstr(ctx.message, "min wall"), "message: %s", ctx.message);
        /* with a wall the demo's layers allow, the quarter wave holds on the meshes */
        o.min_wall = 0.25;
        CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
        if (r.material[0].nt) {
            check_chords_hold(&r, &s, quarter);
            svam_result_free(&ctx, &r);
        }
    }
    scene_free(&ctx, &s);
}

TEST(design_frequency_50ghz_exits_naming_the_conflict_with_the_min_wall)
{
    svam_ctx ctx;
    svam_options o;
    svam_result r;
    scene s;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    svam_options_init(&o);
    o.tolerance = 0; /* one mesh: convergence is test_converge.c's */
    o.design_frequency = 50e9;
    o.layers = 0;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_GEOMETRY);
    CHECK_MSG(strstr(ctx.message, "50 GHz needs layers <= 0.474 mm") &&
              strstr(ctx.message, "< 0.4 mm min wall"), "message: %s", ctx.message);
    CHECK(r.material[0].nt == 0 && r.material[1].nt == 0);
    scene_free(&ctx, &s);
}

static const test_case cases[] = {
    T(report_layer_thickness_matches_chords_on_the_output_meshes),
    T(equal_levels_narrow_the_thickness_spread_measured_on_the_meshes),
    T(design_frequency_5ghz_holds_the_quarter_wave_or_names_the_min_wall),
    T(design_frequency_50ghz_exits_naming_the_conflict_with_the_min_wall),
};

/* measure OUTDIR: chord figures of OUTDIR/material_{1,2}.stl in the box of
 * OUTDIR/inputs/outline.stl. */
static int measure(const char *dir)
{
    svam_ctx ctx;
    svam_mesh m[2], outline;
    chord_stats cs[2];
    char path[4096];
    double ob[6];
    int k, plane;
    svam_ctx_init(&ctx);
    for (k = 0; k < 2; k++) {
        snprintf(path, sizeof path, "%s/material_%d.stl", dir, k + 1);
        if (svam_io_read_mesh(&ctx, path, NULL, &m[k])) {
            fprintf(stderr, "%s\n", ctx.message);
            return 2;
        }
    }
    snprintf(path, sizeof path, "%s/inputs/outline.stl", dir);
    if (svam_io_read_mesh(&ctx, path, NULL, &outline)) {
        fprintf(stderr, "%s\n", ctx.message);
        return 2;
    }
    svam_mesh_bbox(&outline, ob);
    for (plane = 0; plane < 2; plane++) {
        double z0 = 0.5 * (ob[2] + ob[5]);
        if (!chord_measure_in(m, ob, 4000, plane ? &z0 : NULL, cs))
            return 2;
        for (k = 0; k < 2; k++)
            printf("%s material_%d chords: p1 %.4g p5 %.4g p50 %.4g p95 %.4g (%lu points)\n",
                   plane ? "mid-z section" : "volume", k + 1, cs[k].p1, cs[k].p5, cs[k].p50,
                   cs[k].p95, (unsigned long)cs[k].samples);
        printf("%s spread p95/p5 (both materials): %.3g\n", plane ? "mid-z section" : "volume",
               (cs[0].p95 > cs[1].p95 ? cs[0].p95 : cs[1].p95) /
                   (cs[0].p5 < cs[1].p5 ? cs[0].p5 : cs[1].p5));
    }
    for (k = 0; k < 2; k++)
        svam_mesh_free(&ctx, &m[k]);
    svam_mesh_free(&ctx, &outline);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && !strcmp(argv[1], "measure"))
        return measure(argv[2]);
    return test_main(argc, argv, cases, N_CASES(cases));
}
