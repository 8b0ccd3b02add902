/* fem/memory.c — allocation of the module's large arrays through the caller's allocator,
 * with a hint to the kernel that they may be backed by huge pages.
 * Why: filling a freshly allocated array costs one page fault per 4 KiB page. The fem
 * module writes hundreds of MB of new arrays per million unknowns (matrix, hierarchy,
 * vectors), and on virtual machines with expensive faults (measured here: 9.5 µs per page,
 * 1 s CPU per 400 MB) the faults cost more than the arithmetic. With transparent huge pages
 * in "madvise" mode (a common default) the hint makes one fault per 2 MiB instead.
 * The hint is only advice: on memory that is not anonymous, or on other systems, nothing
 * happens; contents and results are the same either way. */
#if defined(__linux__)
#define _DEFAULT_SOURCE
#include <sys/mman.h>
#include <unistd.h>
#endif
#include "fem/internal.h"

/* Below this the hint cannot pay: a huge page is 2 MiB and must lie inside the array. */
#define SVAM__HUGE_MIN ((size_t)4 << 20)

static void advise_huge(void *p, size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    long pg = sysconf(_SC_PAGESIZE);
    uintptr_t a, e;
    if (!p || bytes < SVAM__HUGE_MIN || pg <= 0)
        return;
    a = ((uintptr_t)p + (uintptr_t)pg - 1) & ~((uintptr_t)pg - 1);
    e = ((uintptr_t)p + bytes) & ~((uintptr_t)pg - 1);
    if (e > a)
        (void)madvise((void *)a, e - a, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}

void *svam__fem_array(svam_ctx *ctx, size_t n, size_t size)
{
    void *p = svam__malloc_array(ctx, n, size);
    if (p)
        advise_huge(p, n * size);
    return p;
}

void *svam__fem_zeroed(svam_ctx *ctx, size_t n, size_t size)
{
    void *p = svam__calloc(ctx, n, size);
    if (p)
        advise_huge(p, n * size);
    return p;
}
