/* tests/svam/test_converge.c — the layer interfaces converge with the tolerance: on the
 * demo circuit, the z = 0 section of a run at tolerance T and of a run at T/4, measured
 * on the output meshes alone (tests/svam/section_compare.c), differ by no more than T
 * anywhere on the material-1 boundary and much less than an unadapted run does; the
 * refinement goes where the layers are kept; bad tolerances are refused. Coarse
 * tolerances keep CI fast: bench/converge_bench measures the default ones. */
#include "harness.h"
#include "section_compare.h"
#include "svam/svam.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "scene.h"

static void generate_at(svam_ctx *ctx, const scene *s, double tolerance, svam_result *r)
{
    svam_options o;
    svam_options_init(&o);
    o.tolerance = tolerance;
    CHECK_STATUS(svam_generate(ctx, s->in, s->n, &s->outline, &o, r), SVAM_OK);
    printf("  tolerance %g: %d meshings, %lu tets (%lu near the outline), estimate %.3g mm\n",
           tolerance, r->report.mesh_passes, (unsigned long)r->report.tets,
           (unsigned long)r->report.tets_inside, r->report.interface_error);
}

TEST(generate_interfaces_at_tolerance_t_lie_within_t_of_those_at_t_over_4)
{
    const double T = 1.0;
    svam_ctx ctx;
    scene s;
    svam_result plain, coarse, fine;
    section_difference d_coarse, d_plain;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    generate_at(&ctx, &s, 0, &plain);
    generate_at(&ctx, &s, T, &coarse);
    generate_at(&ctx, &s, T / 4, &fine);
    CHECK(section_compare(coarse.material, fine.material, 2, 0.0, 2000, &d_coarse) == 0);
    CHECK(section_compare(plain.material, fine.material, 2, 0.0, 2000, &d_plain) == 0);
    printf("  z = 0 against tolerance %g: unadapted %.3f of the material area differs "
           "(shift up to %.3g mm), tolerance %g %.3f (shift up to %.3g, p99 %.3g mm)\n",
           T / 4, d_plain.disagreement, d_plain.max_shift, T, d_coarse.disagreement,
           d_coarse.max_shift, d_coarse.p99_shift);
    CHECK(d_coarse.pixels > 100000);
    CHECK_MSG(d_coarse.max_shift <= T, "interfaces moved %g mm between tolerance %g and %g",
              d_coarse.max_shift, T, T / 4);
    /* measured here: 0.150 of the area and 0.80 mm against 0.275 and 2.88 mm unadapted */
    CHECK_MSG(d_coarse.disagreement < 0.6 * d_plain.disagreement &&
                  d_coarse.max_shift < 0.5 * d_plain.max_shift,
              "adapted %g (shift %g mm) against unadapted %g (%g mm)", d_coarse.disagreement,
              d_coarse.max_shift, d_plain.disagreement, d_plain.max_shift);
    CHECK(coarse.report.mesh_passes >= 2 && fine.report.mesh_passes >= coarse.report.mesh_passes);
    svam_result_free(&ctx, &plain);
    svam_result_free(&ctx, &coarse);
    svam_result_free(&ctx, &fine);
    scene_free(&ctx, &s);
}

TEST(generate_refines_the_mesh_where_the_layers_are_kept)
{
    svam_ctx ctx;
    scene s;
    svam_result plain, adapted;
    double grew_inside, grew_outside;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    generate_at(&ctx, &s, 0, &plain);
    generate_at(&ctx, &s, 1.0, &adapted);
    CHECK(plain.report.mesh_passes == 1 && plain.report.interface_error == 0);
    grew_inside = (double)adapted.report.tets_inside / plain.report.tets_inside;
    grew_outside = (double)adapted.report.tets_outside / plain.report.tets_outside;
    printf("  tets near the outline x%.2f, elsewhere x%.2f\n", grew_inside, grew_outside);
    CHECK(adapted.report.tets_inside + adapted.report.tets_outside == adapted.report.tets);
    CHECK_MSG(grew_inside > 2.0 && grew_inside > 1.5 * grew_outside,
              "near the outline x%g, elsewhere x%g", grew_inside, grew_outside);
    CHECK(adapted.report.interface_error > 0);
    svam_result_free(&ctx, &plain);
    svam_result_free(&ctx, &adapted);
    scene_free(&ctx, &s);
}

TEST(generate_refuses_a_negative_or_non_finite_tolerance_naming_it)
{
    const double bad[3] = {-0.1, NAN, INFINITY};
    svam_ctx ctx;
    scene s;
    int i;
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    for (i = 0; i < 3; i++) {
        svam_options o;
        svam_result r;
        svam_options_init(&o);
        o.tolerance = bad[i];
        CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_E_INVALID_ARG);
        CHECK(strstr(ctx.message, "tolerance") != NULL);
    }
    scene_free(&ctx, &s);
}

TEST(report_json_states_the_tolerance_and_the_estimate_reached)
{
    svam_ctx ctx;
    scene s;
    svam_options o;
    svam_result r;
    char *json = NULL, want[64];
    svam_ctx_init(&ctx);
    scene_demo(&ctx, &s);
    svam_options_init(&o);
    CHECK(o.tolerance > 0.02 - 1e-12 && o.tolerance < 0.1 + 1e-12);
    o.tolerance = 0.75;
    CHECK_STATUS(svam_generate(&ctx, s.in, s.n, &s.outline, &o, &r), SVAM_OK);
    CHECK_STATUS(svam_report_json(&ctx, &r.report, &o, s.in, s.n, &json), SVAM_OK);
    CHECK(strstr(json, "\"tolerance\": 0.75") != NULL);
    snprintf(want, sizeof want, "\"passes\": %d", r.report.mesh_passes);
    CHECK(strstr(json, want) != NULL);
    CHECK(strstr(json, "\"interface_error_mm\": ") != NULL);
    svam_free(&ctx, json);
    svam_result_free(&ctx, &r);
    scene_free(&ctx, &s);
}

static const test_case cases[] = {
    T(generate_interfaces_at_tolerance_t_lie_within_t_of_those_at_t_over_4),
    T(generate_refines_the_mesh_where_the_layers_are_kept),
    T(generate_refuses_a_negative_or_non_finite_tolerance_naming_it),
    T(report_json_states_the_tolerance_and_the_estimate_reached),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
