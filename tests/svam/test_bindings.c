/* tests/svam/test_bindings.c — the entry points for language bindings (ctypes, cffi)
 * that cannot mirror svam's structs: the sizes they report are the structs' own, each
 * option name writes its own field and nothing else, unknown names are refused. */
#include "harness.h"
#include "svam/svam.h"
#include <math.h>
#include <stddef.h>
#include <string.h>

TEST(bindings_sizeof_functions_match_the_public_structs)
{
    CHECK(svam_sizeof_ctx() == sizeof(svam_ctx));
    CHECK(svam_sizeof_options() == sizeof(svam_options));
    CHECK(svam_sizeof_result() == sizeof(svam_result));
}

typedef struct named_double {
    const char *name;
    size_t offset;
} named_double;

/* Setting one name changes exactly that field: compare with a copy changed by hand. */
TEST(bindings_options_set_writes_only_the_named_field)
{
    static const named_double doubles[] = {
        {"fill", offsetof(svam_options, fill)},
        {"eps1", offsetof(svam_options, eps1)},
        {"eps2", offsetof(svam_options, eps2)},
        {"box_scale", offsetof(svam_options, box_scale)},
        {"spacing", offsetof(svam_options, spacing)},
        {"mesh_size", offsetof(svam_options, mesh_size)},
        {"quality", offsetof(svam_options, quality)},
        {"solver_tol", offsetof(svam_options, solver_tol)},
        {"min_wall", offsetof(svam_options, min_wall)},
        {"design_frequency", offsetof(svam_options, design_frequency)},
    };
    svam_options o, want;
    size_t i;
    for (i = 0; i < N_CASES(doubles); i++) {
        const double v = 0.375 + (double)i; /* exact in binary: compared with == */
        svam_options_init(&o);
        memcpy(&want, &o, sizeof o); /* padding included, for memcmp */
        memcpy((char *)&want + doubles[i].offset, &v, sizeof v);
        CHECK_STATUS(svam_options_set(&o, doubles[i].name, v), SVAM_OK);
        CHECK_MSG(memcmp(&o, &want, sizeof o) == 0, "option %s", doubles[i].name);
    }
    svam_options_init(&o);
    memcpy(&want, &o, sizeof o);
    want.layers = 12, want.max_tets = 5000, want.check_outputs = 0, want.fill_by_volume = 0;
    want.float_output = 0;
    CHECK_STATUS(svam_options_set(&o, "layers", 12), SVAM_OK);
    CHECK_STATUS(svam_options_set(&o, "max_tets", 5000), SVAM_OK);
    CHECK_STATUS(svam_options_set(&o, "check_outputs", 0), SVAM_OK);
    CHECK_STATUS(svam_options_set(&o, "fill_by_volume", 0), SVAM_OK);
    CHECK_STATUS(svam_options_set(&o, "float_output", 0), SVAM_OK);
    CHECK(memcmp(&o, &want, sizeof o) == 0);
    CHECK_STATUS(svam_options_set(&o, "check_outputs", -3), SVAM_OK); /* non-zero = on */
    CHECK(o.check_outputs == 1);
}

/* Integer fields cannot hold NaN, infinities, negative sizes or huge values: every one
 * of them is refused the same way, the field unchanged (never an undefined conversion,
 * never a silent default). */
TEST(bindings_options_set_refuses_values_an_integer_field_cannot_hold)
{
    static const char *const fields[] = { "layers", "max_tets", "max_memory_mb" };
    static const double bad[] = { NAN, INFINITY, -INFINITY, 1e300 };
    svam_options o, before;
    size_t i, j;
    svam_options_init(&o);
    o.layers = 8, o.max_tets = 7, o.max_memory_mb = 9;
    before = o;
    for (i = 0; i < 3; i++)
        for (j = 0; j < sizeof bad / sizeof bad[0]; j++)
            CHECK_STATUS(svam_options_set(&o, fields[i], bad[j]), SVAM_E_INVALID_ARG);
    CHECK_STATUS(svam_options_set(&o, "max_tets", -1), SVAM_E_INVALID_ARG);
    CHECK_STATUS(svam_options_set(&o, "max_memory_mb", -1), SVAM_E_INVALID_ARG);
    CHECK(o.layers == before.layers && o.max_tets == before.max_tets &&
          o.max_memory_mb == before.max_memory_mb);
    CHECK_STATUS(svam_options_set(&o, "max_tets", 0), SVAM_OK);
    CHECK(o.max_tets == 0);
    CHECK_STATUS(svam_options_set(&o, "layers", -3), SVAM_OK); /* held: generate refuses it */
    CHECK(o.layers == -3);
}

TEST(bindings_options_set_refuses_unknown_names_and_changes_nothing)
{
    static const char *const bad[] = {"", "Layers", "layer", "fill ", "struct_size", "eps"};
    svam_options o, before;
    size_t i;
    svam_options_init(&o);
    memcpy(&before, &o, sizeof o);
    for (i = 0; i < N_CASES(bad); i++)
        CHECK_STATUS(svam_options_set(&o, bad[i], 1), SVAM_E_INVALID_ARG);
    CHECK(o.layers == before.layers && o.max_tets == before.max_tets &&
          o.max_memory_mb == before.max_memory_mb);
}

TEST(bindings_result_material_is_null_outside_0_and_1)
{
    svam_result res;
    memset(&res, 0, sizeof res);
    CHECK(svam_result_material(&res, 0) == &res.material[0]);
    CHECK(svam_result_material(&res, 1) == &res.material[1]);
    CHECK(svam_result_material(&res, -1) == NULL);
    CHECK(svam_result_material(&res, 2) == NULL);
    CHECK(svam_result_report(&res) == &res.report);
}

static const test_case cases[] = {
    T(bindings_sizeof_functions_match_the_public_structs),
    T(bindings_options_set_writes_only_the_named_field),
    T(bindings_options_set_refuses_values_an_integer_field_cannot_hold),
    T(bindings_options_set_refuses_unknown_names_and_changes_nothing),
    T(bindings_result_material_is_null_outside_0_and_1),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
