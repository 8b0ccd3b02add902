/* tests/harness.h — a tiny test runner: named test functions, non-fatal checks, and a
 * counting allocator that proves each test frees what it allocates.
 *
 *   TEST(delaunay_empty_sphere_on_grid_points) { ... CHECK(x == 3); ... }
 *   static const test_case cases[] = { T(delaunay_empty_sphere_on_grid_points), ... };
 *   int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
 *
 * `prog NAME` runs one case (what meson registers, one meson test per case);
 * `prog` runs all. Exit status 0 = every check passed. */
#ifndef SVAM_TEST_HARNESS_H
#define SVAM_TEST_HARNESS_H

#include "svam/common.h"
#include <stdio.h>
#include <stddef.h>

typedef struct test_case {
    const char *name;
    void (*fn)(void);
} test_case;

#define TEST(name) static void name(void)
#define T(name) { #name, name }
#define N_CASES(a) (sizeof(a) / sizeof((a)[0]))

extern int test_failures;
extern int test_checks;

#define CHECK(cond) test_check((cond) != 0, #cond, __FILE__, __LINE__)
#define CHECK_MSG(cond, ...) test_check_msg((cond) != 0, #cond, __FILE__, __LINE__, __VA_ARGS__)
/* Equal doubles within an absolute-or-relative tolerance. */
#define CHECK_NEAR(a, b, tol) test_check_near((a), (b), (tol), #a, #b, __FILE__, __LINE__)
#define CHECK_STATUS(expr, want) test_check_status((expr), (want), #expr, __FILE__, __LINE__)

int test_check(int ok, const char *expr, const char *file, int line);
int test_check_msg(int ok, const char *expr, const char *file, int line, const char *fmt, ...);
int test_check_near(double a, double b, double tol, const char *ea, const char *eb,
                    const char *file, int line);
int test_check_status(int got, int want, const char *expr, const char *file, int line);

/* A context whose allocator counts live blocks and bytes and can be told to fail the
 * k-th allocation (fail_at = k, 1-based; 0 = never). */
typedef struct test_alloc {
    long live_blocks;
    long total_allocs;
    long fail_at;
    size_t live_bytes;
    size_t peak_bytes;
} test_alloc;

/* Initialise ctx with a counting allocator backed by ta. */
void test_ctx_init(svam_ctx *ctx, test_alloc *ta);
/* CHECK that no block is live any more. */
#define CHECK_NO_LEAKS(ta) CHECK_MSG((ta)->live_blocks == 0, "%ld blocks leaked", (ta)->live_blocks)

/* Directory for scratch files of this test (created; inside the build tree). */
const char *test_tmpdir(void);
/* Directory of the source tree's tests/ folder (for data files). */
const char *test_srcdir(void);

int test_main(int argc, char **argv, const test_case *cases, size_t n);

#endif
