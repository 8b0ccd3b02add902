/* core/common.c — status names, contexts, allocation, messages, growable arrays. */
#if defined(__linux__)
#define _DEFAULT_SOURCE
#include <sys/mman.h>
#include <unistd.h>
#endif
#include "internal.h"
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

const char *svam_version(void) { return SVAM_VERSION_STRING; }

const char *svam_status_name(svam_status s)
{
    switch (s) {
    case SVAM_OK: return "SVAM_OK";
    case SVAM_E_NOMEM: return "SVAM_E_NOMEM";
    case SVAM_E_INVALID_ARG: return "SVAM_E_INVALID_ARG";
    case SVAM_E_IO: return "SVAM_E_IO";
    case SVAM_E_PARSE: return "SVAM_E_PARSE";
    case SVAM_E_BAD_MESH: return "SVAM_E_BAD_MESH";
    case SVAM_E_GEOMETRY: return "SVAM_E_GEOMETRY";
    case SVAM_E_TETGEN: return "SVAM_E_TETGEN";
    case SVAM_E_NOT_CONVERGED: return "SVAM_E_NOT_CONVERGED";
    case SVAM_E_CANCELLED: return "SVAM_E_CANCELLED";
    case SVAM_E_LIMIT: return "SVAM_E_LIMIT";
    case SVAM_E_UNSUPPORTED: return "SVAM_E_UNSUPPORTED";
    case SVAM_E_INTERNAL: return "SVAM_E_INTERNAL";
    }
    return "SVAM_E_UNKNOWN";
}

void svam_ctx_init(svam_ctx *ctx)
{
    memset(ctx, 0, sizeof *ctx);
    ctx->struct_size = sizeof *ctx;
}

/* What is wrong with a context the library must refuse (common.h), or NULL when it is
 * usable: a struct_size other than this library's (a context not made by svam_ctx_init,
 * or one from another version's header), or an allocator with some members set and
 * others NULL (svam would call the NULL one, or free a block with the wrong allocator). */
static const char *ctx_defect(const svam_ctx *ctx)
{
    const svam_allocator *a = &ctx->allocator;
    int set = (a->malloc_fn != NULL) + (a->realloc_fn != NULL) + (a->free_fn != NULL);
    if (ctx->struct_size != sizeof *ctx)
        return "struct_size is not this library's sizeof(svam_ctx) (call svam_ctx_init)";
    if (set != 0 && set != 3)
        return "the allocator is partly filled (set malloc_fn, realloc_fn and free_fn, or none)";
    return NULL;
}

static int uses_custom_allocator(const svam_ctx *ctx)
{
    return ctx->allocator.malloc_fn != NULL;
}

/* Large arrays are advised as candidates for transparent huge pages before they are
 * first written. Why: filling fresh memory costs one page fault per 4 KiB page, and on
 * virtual machines a fault is expensive (measured here: 8-9.5 µs per page, so 80 MB of
 * Boolean scratch cost 0.1 s of faults, a third of the operation). With transparent huge
 * pages in "madvise" mode (a common default) the advice makes one fault per 2 MiB. It is
 * only advice: on memory that is not anonymous, or on other systems, nothing happens, and
 * contents and results are the same either way. Below 4 MiB it cannot pay: a huge page is
 * 2 MiB and must lie inside the array. */
#define SVAM__HUGE_MIN ((size_t)4 << 20)

static void *advise_huge(void *p, size_t bytes)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    long pg;
    uintptr_t a, e;
    if (!p || bytes < SVAM__HUGE_MIN)
        return p;
    pg = sysconf(_SC_PAGESIZE);
    if (pg <= 0)
        return p;
    a = ((uintptr_t)p + (uintptr_t)pg - 1) & ~((uintptr_t)pg - 1);
    e = ((uintptr_t)p + bytes) & ~((uintptr_t)pg - 1);
    if (e > a)
        (void)madvise((void *)a, e - a, MADV_HUGEPAGE);
#else
    (void)bytes;
#endif
    return p;
}

void *svam__malloc(svam_ctx *ctx, size_t size)
{
    if (ctx_defect(ctx))
        return NULL; /* the failure is reported as SVAM_E_INVALID_ARG by svam__fail */
    if (size == 0)
        size = 1;
    if (uses_custom_allocator(ctx))
        return advise_huge(ctx->allocator.malloc_fn(ctx->allocator.user, size), size);
    return advise_huge(malloc(size), size);
}

void *svam__malloc_array(svam_ctx *ctx, size_t n, size_t size)
{
    if (size != 0 && n > (size_t)-1 / size)
        return NULL;
    return svam__malloc(ctx, n * size);
}

void *svam__calloc(svam_ctx *ctx, size_t n, size_t size)
{
    void *p = svam__malloc_array(ctx, n, size);
    if (p)
        memset(p, 0, n * size);
    return p;
}

void *svam__realloc_array(svam_ctx *ctx, void *ptr, size_t n, size_t size)
{
    size_t bytes;
    if (size != 0 && n > (size_t)-1 / size)
        return NULL;
    bytes = n * size;
    if (bytes == 0)
        bytes = 1;
    if (ctx_defect(ctx))
        return NULL;
    if (uses_custom_allocator(ctx))
        return advise_huge(ctx->allocator.realloc_fn(ctx->allocator.user, ptr, bytes), bytes);
    return advise_huge(realloc(ptr, bytes), bytes);
}

void svam__free(svam_ctx *ctx, void *ptr)
{
    if (!ptr)
        return;
    if (ctx->allocator.free_fn)
        ctx->allocator.free_fn(ctx->allocator.user, ptr);
    else if (!ctx->allocator.malloc_fn && !ctx->allocator.realloc_fn)
        free(ptr);
    /* else a partly filled allocator without free_fn: svam__malloc refused it, so the block
     * is not svam's, and there is no function to free it with */
}

svam_status svam__ctx_check(svam_ctx *ctx)
{
    const char *defect = ctx_defect(ctx);
    if (defect)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "svam_ctx: %s", defect);
    return SVAM_OK;
}

svam_status svam__options_check(svam_ctx *ctx, const void *opt, size_t size, const char *name)
{
    size_t given;
    if (!opt)
        return SVAM_OK;
    memcpy(&given, opt, sizeof given); /* struct_size is every options struct's first member */
    if (given != size)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "%s: struct_size %lu is not this library's %lu (call %s_init)", name,
                          (unsigned long)given, (unsigned long)size, name);
    return SVAM_OK;
}

svam_status svam__fail(svam_ctx *ctx, svam_status status, const char *fmt, ...)
{
    va_list ap;
    /* An allocation refused because the context is unusable is the caller's argument
     * error, not a lack of memory. */
    if (status == SVAM_E_NOMEM && ctx_defect(ctx))
        return svam__ctx_check(ctx);
    va_start(ap, fmt);
    vsnprintf(ctx->message, sizeof ctx->message, fmt, ap);
    va_end(ap);
    return status;
}

svam_status svam__nomem(svam_ctx *ctx, const char *what)
{
    return svam__fail(ctx, SVAM_E_NOMEM, "out of memory (%s)", what);
}

svam_status svam__prefix(svam_ctx *ctx, svam_status status, const char *fmt, ...)
{
    char prefix[SVAM_MESSAGE_SIZE];
    size_t plen, mlen;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    /* "<prefix>: <old message>", truncated to the buffer */
    ctx->message[sizeof ctx->message - 1] = '\0';
    plen = strlen(prefix);
    if (plen > sizeof ctx->message - 3)
        plen = sizeof ctx->message - 3;
    mlen = strlen(ctx->message);
    if (plen + 2 + mlen > sizeof ctx->message - 1)
        mlen = sizeof ctx->message - 1 - plen - 2;
    memmove(ctx->message + plen + 2, ctx->message, mlen);
    memcpy(ctx->message, prefix, plen);
    ctx->message[plen] = ':';
    ctx->message[plen + 1] = ' ';
    ctx->message[plen + 2 + mlen] = '\0';
    return status;
}

void svam__log(svam_ctx *ctx, int level, const char *fmt, ...)
{
    char text[SVAM_MESSAGE_SIZE];
    va_list ap;
    if (!ctx->log)
        return;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    ctx->log(ctx->log_user, level, text);
}

svam_status svam__progress(svam_ctx *ctx, const char *stage, double fraction)
{
    if (ctx->progress && ctx->progress(ctx->progress_user, stage, fraction))
        return svam__fail(ctx, SVAM_E_CANCELLED, "cancelled by the caller during %s", stage);
    return SVAM_OK;
}

void svam__vec_init(svam__vec *v, size_t elem_size)
{
    v->data = NULL;
    v->len = 0;
    v->cap = 0;
    v->elem = elem_size;
}

svam_status svam__vec_reserve(svam_ctx *ctx, svam__vec *v, size_t n)
{
    size_t cap;
    void *p;
    if (n <= v->cap)
        return SVAM_OK;
    cap = v->cap ? v->cap : 16;
    while (cap < n) {
        if (cap > (size_t)-1 / 2)
            return svam__nomem(ctx, "array growth");
        cap *= 2;
    }
    p = svam__realloc_array(ctx, v->data, cap, v->elem);
    if (!p)
        return svam__nomem(ctx, "array growth");
    v->data = p;
    v->cap = cap;
    return SVAM_OK;
}

svam_status svam__vec_push(svam_ctx *ctx, svam__vec *v, const void *src, size_t count)
{
    svam_status st;
    if (count == 0)
        return SVAM_OK;
    if (count > (size_t)-1 - v->len)
        return svam__nomem(ctx, "array growth");
    st = svam__vec_reserve(ctx, v, v->len + count);
    if (st)
        return st;
    if (src)
        memcpy((char *)v->data + v->len * v->elem, src, count * v->elem);
    else
        memset((char *)v->data + v->len * v->elem, 0, count * v->elem);
    v->len += count;
    return SVAM_OK;
}

void svam__vec_free(svam_ctx *ctx, svam__vec *v)
{
    svam__free(ctx, v->data);
    v->data = NULL;
    v->len = v->cap = 0;
}

void *svam__vec_release(svam__vec *v)
{
    void *p = v->data;
    v->data = NULL;
    v->len = v->cap = 0;
    return p;
}

void svam_mesh_free(svam_ctx *ctx, svam_mesh *m)
{
    if (!m)
        return;
    svam__free(ctx, m->V);
    svam__free(ctx, m->T);
    memset(m, 0, sizeof *m);
}

svam_status svam_mesh_copy(svam_ctx *ctx, const svam_mesh *src, svam_mesh *dst)
{
    svam_mesh out;
    memset(&out, 0, sizeof out);
    out.V = (double *)svam__malloc_array(ctx, src->nv * 3, sizeof(double));
    out.T = (uint32_t *)svam__malloc_array(ctx, src->nt * 3, sizeof(uint32_t));
    if (!out.V || !out.T) {
        svam_mesh_free(ctx, &out);
        return svam__nomem(ctx, "mesh copy");
    }
    if (src->nv)
        memcpy(out.V, src->V, src->nv * 3 * sizeof(double));
    if (src->nt)
        memcpy(out.T, src->T, src->nt * 3 * sizeof(uint32_t));
    out.nv = src->nv;
    out.nt = src->nt;
    *dst = out;
    return SVAM_OK;
}

void svam_tetmesh_free(svam_ctx *ctx, svam_tetmesh *m)
{
    if (!m)
        return;
    svam__free(ctx, m->V);
    svam__free(ctx, m->T);
    svam__free(ctx, m->region);
    svam__free(ctx, m->F);
    svam__free(ctx, m->fmarker);
    svam__free(ctx, m->N);
    memset(m, 0, sizeof *m);
}
