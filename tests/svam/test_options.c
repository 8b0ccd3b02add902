/* tests/svam/test_options.c — svam_generate's options: every out-of-range value is
 * refused before any work with SVAM_E_INVALID_ARG, a message naming the option, a zeroed
 * result and nothing left allocated; float_output keeps its contract. */
#include "harness.h"
#include "svam/svam.h"
#include <math.h>
#include <string.h>

/* A 3×2×2 box and a 2×2×2 box side by side in an 18×10×8 outline. */
static void two_boxes(svam_ctx *ctx, svam_mesh parts[2], svam_input in[2], svam_mesh *outline)
{
    static const double size_a[3] = {3, 2, 2}, size_b[3] = {2, 2, 2}, size_o[3] = {18, 10, 8};
    svam_placement pa, pb;
    memset(&pa, 0, sizeof pa), memset(&pb, 0, sizeof pb);
    pa.translate[0] = -4, pb.translate[0] = 4;
    CHECK_STATUS(svam_shape_box(ctx, size_a, &pa, &parts[0]), SVAM_OK);
    CHECK_STATUS(svam_shape_box(ctx, size_b, &pb, &parts[1]), SVAM_OK);
    CHECK_STATUS(svam_shape_box(ctx, size_o, NULL, outline), SVAM_OK);
    in[0].mesh = &parts[0], in[0].name = "a";
    in[1].mesh = &parts[1], in[1].name = "b";
}

typedef struct bad_option {
    const char *field; /* for the failure message */
    double value;
    const char *says;  /* what ctx.message must contain */
} bad_option;

static void set_field(svam_options *o, const char *field, double v)
{
    if (!strcmp(field, "struct_size"))
        o->struct_size = (size_t)v;
    else if (!strcmp(field, "layers"))
        o->layers = (int)v;
    else
        CHECK_STATUS(svam_options_set(o, field, v), SVAM_OK);
}

TEST(generate_refuses_each_out_of_range_option_naming_it)
{
    static const bad_option bad[] = {
        {"struct_size", 8, "struct_size"},
        {"layers", 1001, "layers must be 1..1000"},
        {"fill", 1, "fill factor"},
        {"fill", 0, "fill factor"},
        {"eps2", 0, "permittivities"},
        {"eps1", INFINITY, "permittivities"},
        {"box_scale", 1.4, "box scale"},
        {"box_scale", 1001, "box scale"},
        {"spacing", -1e-9, "spacing"},
        {"mesh_size", NAN, "mesh size"},
        {"quality", 1.1, "quality"},
        {"quality", -INFINITY, "quality"},
        {"solver_tol", 1, "solver tolerance"},
        {"solver_tol", 0, "solver tolerance"},
        {"min_wall", -0.1, "minimum wall"},
        {"design_frequency", -1, "design frequency"},
        {"design_frequency", NAN, "design frequency"},
    };
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh parts[2], outline;
    svam_input in[2];
    svam_options o;
    svam_result r, zero;
    size_t i;
    test_ctx_init(&ctx, &ta);
    two_boxes(&ctx, parts, in, &outline);
    memset(&zero, 0, sizeof zero);
    for (i = 0; i < N_CASES(bad); i++) {
        const long blocks = ta.live_blocks, allocs = ta.total_allocs;
        svam_options_init(&o);
        set_field(&o, bad[i].field, bad[i].value);
        memset(&r, 0xA5, sizeof r);
        CHECK_STATUS(svam_generate(&ctx, in, 2, &outline, &o, &r), SVAM_E_INVALID_ARG);
        CHECK_MSG(strstr(ctx.message, bad[i].says) != NULL, "%s = %g: message '%s'",
                  bad[i].field, bad[i].value, ctx.message);
        CHECK_MSG(memcmp(&r, &zero, sizeof r) == 0, "%s: result not zeroed", bad[i].field);
        /* refused before any work: not one allocation */
        CHECK_MSG(ta.total_allocs == allocs && ta.live_blocks == blocks, "%s: %ld allocations",
                  bad[i].field, ta.total_allocs - allocs);
    }
    svam_mesh_free(&ctx, &parts[0]), svam_mesh_free(&ctx, &parts[1]);
    svam_mesh_free(&ctx, &outline);
    CHECK_NO_LEAKS(&ta);
}

/* float_output's contract: either every material coordinate is a float32 value (a binary
 * STL keeps the checked mesh bit for bit), or the report warns that rounding would break
 * the solids and the doubles are kept; in both cases the materials are valid solids.
 * On the two-box scene the rounding (with its edge collapses) succeeds: no warning. */
TEST(generate_float_output_is_float32_exact_or_warned_and_solids_stay_valid)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh parts[2], outline;
    svam_input in[2];
    svam_options o;
    svam_result r;
    int k, w, warned = 0;
    size_t inexact[2] = {0, 0};
    test_ctx_init(&ctx, &ta);
    two_boxes(&ctx, parts, in, &outline);
    svam_options_init(&o);
    o.layers = 4;
    o.float_output = 1;
    o.tolerance = 0;
    if (CHECK_STATUS(svam_generate(&ctx, in, 2, &outline, &o, &r), SVAM_OK)) {
        for (w = 0; w < r.report.nwarnings; w++)
            warned += strstr(r.report.warnings[w], "float32 rounding would break") != NULL;
        for (k = 0; k < 2; k++) {
            const svam_mesh *m = &r.material[k];
            svam_mesh_report rep;
            size_t i;
            for (i = 0; i < 3 * m->nv; i++)
                inexact[k] += (double)(float)m->V[i] != m->V[i];
            CHECK(m->nt > 0);
            CHECK_STATUS(svam_mesh_diagnose(&ctx, m, NULL, &rep), SVAM_OK);
            CHECK_MSG(svam_mesh_report_is_solid(&rep), "material_%d is not a valid solid", k + 1);
        }
        CHECK(warned == 0);
        if (!warned)
            CHECK_MSG(inexact[0] + inexact[1] == 0, "no warning, yet %lu + %lu coordinates are "
                      "not float32", (unsigned long)inexact[0], (unsigned long)inexact[1]);
        else
            CHECK_MSG(inexact[0] + inexact[1] > 0, "warned, yet every coordinate is float32");
        svam_result_free(&ctx, &r);
    } else {
        fprintf(stderr, "  %s\n", ctx.message);
    }
    svam_mesh_free(&ctx, &parts[0]), svam_mesh_free(&ctx, &parts[1]);
    svam_mesh_free(&ctx, &outline);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(generate_refuses_each_out_of_range_option_naming_it),
    T(generate_float_output_is_float32_exact_or_warned_and_solids_stay_valid),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
