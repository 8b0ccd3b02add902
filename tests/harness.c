/* tests/harness.c — the test runner and the counting allocator. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int test_failures = 0;
int test_checks = 0;
static const char *current_test = "";

int test_check(int ok, const char *expr, const char *file, int line)
{
    test_checks++;
    if (!ok) {
        test_failures++;
        fprintf(stderr, "FAIL %s: %s:%d: %s\n", current_test, file, line, expr);
    }
    return ok;
}

int test_check_msg(int ok, const char *expr, const char *file, int line, const char *fmt, ...)
{
    test_checks++;
    if (!ok) {
        va_list ap;
        test_failures++;
        fprintf(stderr, "FAIL %s: %s:%d: %s: ", current_test, file, line, expr);
        va_start(ap, fmt);
        vfprintf(stderr, fmt, ap);
        va_end(ap);
        fputc('\n', stderr);
    }
    return ok;
}

int test_check_near(double a, double b, double tol, const char *ea, const char *eb,
                    const char *file, int line)
{
    double scale = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
    int ok = fabs(a - b) <= tol * (scale > 1.0 ? scale : 1.0);
    test_checks++;
    if (!ok) {
        test_failures++;
        fprintf(stderr, "FAIL %s: %s:%d: %s = %.17g vs %s = %.17g (tol %g)\n", current_test,
                file, line, ea, a, eb, b, tol);
    }
    return ok;
}

int test_check_status(int got, int want, const char *expr, const char *file, int line)
{
    test_checks++;
    if (got != want) {
        test_failures++;
        fprintf(stderr, "FAIL %s: %s:%d: %s returned %s, wanted %s\n", current_test, file, line,
                expr, svam_status_name((svam_status)got), svam_status_name((svam_status)want));
    }
    return got == want;
}

/* Each block carries a header with its size so that the allocator can count bytes. */
typedef struct block_header {
    size_t size;
    size_t pad; /* keeps the payload 16-byte aligned */
} block_header;

static void *counting_malloc(void *user, size_t size)
{
    test_alloc *ta = (test_alloc *)user;
    block_header *h;
    ta->total_allocs++;
    if (ta->fail_at && ta->total_allocs == ta->fail_at)
        return NULL;
    h = (block_header *)malloc(sizeof *h + size);
    if (!h)
        return NULL;
    h->size = size;
    ta->live_blocks++;
    ta->live_bytes += size;
    if (ta->live_bytes > ta->peak_bytes)
        ta->peak_bytes = ta->live_bytes;
    return h + 1;
}

static void counting_free(void *user, void *ptr)
{
    test_alloc *ta = (test_alloc *)user;
    block_header *h;
    if (!ptr)
        return;
    h = (block_header *)ptr - 1;
    ta->live_blocks--;
    ta->live_bytes -= h->size;
    free(h);
}

static void *counting_realloc(void *user, void *ptr, size_t size)
{
    test_alloc *ta = (test_alloc *)user;
    block_header *h, *nh;
    if (!ptr)
        return counting_malloc(user, size);
    ta->total_allocs++;
    if (ta->fail_at && ta->total_allocs == ta->fail_at)
        return NULL;
    h = (block_header *)ptr - 1;
    {
        size_t old = h->size;
        nh = (block_header *)realloc(h, sizeof *nh + size);
        if (!nh)
            return NULL;
        nh->size = size;
        ta->live_bytes = ta->live_bytes - old + size;
    }
    if (ta->live_bytes > ta->peak_bytes)
        ta->peak_bytes = ta->live_bytes;
    return nh + 1;
}

void test_ctx_init(svam_ctx *ctx, test_alloc *ta)
{
    memset(ta, 0, sizeof *ta);
    svam_ctx_init(ctx);
    ctx->allocator.malloc_fn = counting_malloc;
    ctx->allocator.realloc_fn = counting_realloc;
    ctx->allocator.free_fn = counting_free;
    ctx->allocator.user = ta;
}

static char tmpdir_buf[4096];

const char *test_tmpdir(void)
{
    if (!tmpdir_buf[0]) {
        const char *base = getenv("SVAM_TEST_TMP");
        snprintf(tmpdir_buf, sizeof tmpdir_buf, "%s/%s", base ? base : "test-tmp", current_test);
        mkdir(base ? base : "test-tmp", 0755);
        mkdir(tmpdir_buf, 0755);
    }
    return tmpdir_buf;
}

const char *test_srcdir(void)
{
    const char *s = getenv("SVAM_TEST_SRCDIR");
    return s ? s : "tests";
}

int test_main(int argc, char **argv, const test_case *cases, size_t n)
{
    size_t i;
    int ran = 0;
    for (i = 0; i < n; i++) {
        if (argc > 1 && strcmp(argv[1], cases[i].name) != 0)
            continue;
        current_test = cases[i].name;
        tmpdir_buf[0] = '\0';
        {
            int before = test_failures;
            cases[i].fn();
            fprintf(stderr, "%s %s\n", test_failures == before ? "ok  " : "FAIL", cases[i].name);
        }
        ran++;
    }
    if (ran == 0) {
        fprintf(stderr, "no test named %s\n", argc > 1 ? argv[1] : "(any)");
        return 2;
    }
    fprintf(stderr, "%d checks, %d failed\n", test_checks, test_failures);
    return test_failures ? 1 : 0;
}
