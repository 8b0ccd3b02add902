/* tests/core/test_core.c — contexts, allocation accounting and growable arrays. */
#include "harness.h"
#include "core/internal.h"
#include <string.h>

TEST(core_status_names_are_distinct_and_ok_is_zero)
{
    int i, j;
    CHECK(SVAM_OK == 0);
    CHECK(strcmp(svam_status_name(SVAM_OK), "SVAM_OK") == 0);
    for (i = 0; i <= SVAM_E_INTERNAL; i++)
        for (j = i + 1; j <= SVAM_E_INTERNAL; j++)
            CHECK(strcmp(svam_status_name((svam_status)i), svam_status_name((svam_status)j)) != 0);
}

TEST(core_vec_grows_and_frees_everything)
{
    svam_ctx ctx;
    test_alloc ta;
    svam__vec v;
    int i;
    test_ctx_init(&ctx, &ta);
    svam__vec_init(&v, sizeof(int));
    for (i = 0; i < 10000; i++)
        CHECK_STATUS(svam__vec_push(&ctx, &v, &i, 1), SVAM_OK);
    CHECK(v.len == 10000);
    for (i = 0; i < 10000; i++)
        if (SVAM__VEC_AT(&v, int, i) != i)
            break;
    CHECK(i == 10000);
    svam__vec_free(&ctx, &v);
    CHECK_NO_LEAKS(&ta);
}

TEST(core_failed_allocation_reports_nomem_and_keeps_old_block)
{
    svam_ctx ctx;
    test_alloc ta;
    svam__vec v;
    int x = 7;
    test_ctx_init(&ctx, &ta);
    svam__vec_init(&v, sizeof(int));
    CHECK_STATUS(svam__vec_push(&ctx, &v, &x, 1), SVAM_OK);
    ta.fail_at = ta.total_allocs + 1;
    CHECK_STATUS(svam__vec_push(&ctx, &v, NULL, 1000), SVAM_E_NOMEM);
    CHECK(strstr(ctx.message, "out of memory") != NULL);
    CHECK(v.len == 1 && SVAM__VEC_AT(&v, int, 0) == 7);
    svam__vec_free(&ctx, &v);
    CHECK_NO_LEAKS(&ta);
}

TEST(core_array_allocation_refuses_overflowing_sizes)
{
    svam_ctx ctx;
    test_alloc ta;
    test_ctx_init(&ctx, &ta);
    CHECK(svam__malloc_array(&ctx, (size_t)-1 / 4, 8) == NULL);
    CHECK(svam__realloc_array(&ctx, NULL, (size_t)-1 / 2, 3) == NULL);
    CHECK_NO_LEAKS(&ta);
}

static int cancel_at_half(void *user, const char *stage, double fraction)
{
    (void)user;
    (void)stage;
    return fraction >= 0.5;
}

TEST(core_progress_callback_cancels)
{
    svam_ctx ctx;
    svam_ctx_init(&ctx);
    ctx.progress = cancel_at_half;
    CHECK_STATUS(svam__progress(&ctx, "fem", 0.25), SVAM_OK);
    CHECK_STATUS(svam__progress(&ctx, "fem", 0.5), SVAM_E_CANCELLED);
    CHECK(strstr(ctx.message, "fem") != NULL);
}

static const test_case cases[] = {
    T(core_status_names_are_distinct_and_ok_is_zero),
    T(core_vec_grows_and_frees_everything),
    T(core_failed_allocation_reports_nomem_and_keeps_old_block),
    T(core_array_allocation_refuses_overflowing_sizes),
    T(core_progress_callback_cancels),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
