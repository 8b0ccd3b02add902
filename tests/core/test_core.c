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

/* A pool over the counting allocator; ctx allocates through the pool. */
static svam_pool *pooled_ctx(svam_ctx *ctx, test_alloc *ta, size_t max_kept)
{
    svam_ctx base;
    svam_pool *pool = NULL;
    test_ctx_init(&base, ta);
    CHECK_STATUS(svam_pool_create(&base.allocator, max_kept, &pool), SVAM_OK);
    svam_ctx_init(ctx);
    if (pool)
        ctx->allocator = svam_pool_allocator(pool);
    return pool;
}

TEST(core_pool_hands_a_freed_block_to_the_next_request_of_its_class)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_pool *pool = pooled_ctx(&ctx, &ta, 0);
    size_t live, kept;
    void *a, *b, *c;
    if (!pool)
        return;
    a = svam__malloc(&ctx, (size_t)1 << 20);
    CHECK(a != NULL);
    svam__free(&ctx, a);
    svam_pool_stats(pool, &live, &kept);
    CHECK(live == 0 && kept == (size_t)1 << 20);
    b = svam__malloc(&ctx, 1000000); /* rounds up to the same class: 1 MiB */
    CHECK(b == a);
    c = svam__malloc(&ctx, 300000); /* another class: fresh */
    CHECK(c != NULL && c != a);
    svam_pool_stats(pool, &live, &kept);
    CHECK(kept == 0 && live >= (size_t)1 << 20 && live < ((size_t)1 << 20) + 300000 * 5 / 4 + 1);
    svam__free(&ctx, b);
    svam__free(&ctx, c);
    CHECK(ta.live_blocks == 3); /* the pool and its two kept blocks */
    svam_pool_trim(pool);
    svam_pool_stats(pool, &live, &kept);
    CHECK(live == 0 && kept == 0 && ta.live_blocks == 1);
    svam_pool_destroy(pool);
    CHECK_NO_LEAKS(&ta);
}

TEST(core_pool_realloc_keeps_contents_through_every_class_and_back)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_pool *pool = pooled_ctx(&ctx, &ta, 0);
    unsigned char *p = NULL, *q;
    size_t n, i, old = 0, ok = 1;
    if (!pool)
        return;
    /* grow from 100 bytes to 8 MB by ~1.3x steps, each time checking the old prefix and
       writing the new part; then shrink back */
    for (n = 100; n < ((size_t)8 << 20); old = n, n = n * 4 / 3 + 1) {
        q = (unsigned char *)svam__realloc_array(&ctx, p, n, 1);
        CHECK(q != NULL);
        if (!q)
            break;
        p = q;
        for (i = 0; i < old && ok; i++)
            ok = p[i] == (unsigned char)(i * 7 + 3);
        for (i = 0; i < n; i++)
            p[i] = (unsigned char)(i * 7 + 3);
    }
    CHECK(ok);
    for (n = old / 3; p && n > 10; n /= 3) {
        q = (unsigned char *)svam__realloc_array(&ctx, p, n, 1);
        CHECK(q != NULL);
        if (!q)
            break;
        p = q;
        for (i = 0; i < n && ok; i++)
            ok = p[i] == (unsigned char)(i * 7 + 3);
    }
    CHECK(ok);
    svam__free(&ctx, p);
    svam_pool_destroy(pool);
    CHECK_NO_LEAKS(&ta);
}

TEST(core_pool_keeps_no_more_than_its_limit)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_pool *pool = pooled_ctx(&ctx, &ta, (size_t)3 << 19); /* 1.5 MiB */
    size_t kept;
    void *a, *b;
    if (!pool)
        return;
    a = svam__malloc(&ctx, (size_t)1 << 20);
    b = svam__malloc(&ctx, (size_t)1 << 20);
    CHECK(a && b);
    svam__free(&ctx, a);
    svam__free(&ctx, b); /* over the limit: back to the counting allocator */
    svam_pool_stats(pool, NULL, &kept);
    CHECK(kept == (size_t)1 << 20);
    CHECK(ta.live_blocks == 2);
    svam_pool_destroy(pool);
    CHECK_NO_LEAKS(&ta);
}

TEST(core_pool_passes_allocation_failures_through_and_leaks_nothing)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_pool *pool = pooled_ctx(&ctx, &ta, 0);
    svam__vec v;
    int x = 5;
    svam_allocator half;
    if (!pool)
        return;
    svam__vec_init(&v, sizeof(int));
    CHECK_STATUS(svam__vec_push(&ctx, &v, &x, 1), SVAM_OK);
    ta.fail_at = ta.total_allocs + 1;
    CHECK_STATUS(svam__vec_push(&ctx, &v, NULL, 100000), SVAM_E_NOMEM);
    ta.fail_at = 0;
    CHECK(v.len == 1 && SVAM__VEC_AT(&v, int, 0) == 5);
    svam__vec_free(&ctx, &v);
    svam_pool_destroy(pool);
    CHECK_NO_LEAKS(&ta);
    /* a backing allocator without free is refused */
    memset(&half, 0, sizeof half);
    half.malloc_fn = ctx.allocator.malloc_fn;
    pool = (svam_pool *)&x;
    CHECK_STATUS(svam_pool_create(&half, 0, &pool), SVAM_E_INVALID_ARG);
    CHECK(pool == NULL);
    CHECK_STATUS(svam_pool_create(NULL, 0, NULL), SVAM_E_INVALID_ARG);
}

static const test_case cases[] = {
    T(core_status_names_are_distinct_and_ok_is_zero),
    T(core_vec_grows_and_frees_everything),
    T(core_failed_allocation_reports_nomem_and_keeps_old_block),
    T(core_array_allocation_refuses_overflowing_sizes),
    T(core_progress_callback_cancels),
    T(core_pool_hands_a_freed_block_to_the_next_request_of_its_class),
    T(core_pool_realloc_keeps_contents_through_every_class_and_back),
    T(core_pool_keeps_no_more_than_its_limit),
    T(core_pool_passes_allocation_failures_through_and_leaks_nothing),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
