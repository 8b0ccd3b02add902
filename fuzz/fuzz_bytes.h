/* fuzz/fuzz_bytes.h — what the scene fuzzers (fuzz_generate.c, fuzz_csg.c) share: the
 * trap that reports a broken property, the fuzz bytes read as a stream, and a counting
 * allocator that proves a run freed everything it allocated. */
#ifndef SVAM_FUZZ_BYTES_H
#define SVAM_FUZZ_BYTES_H

#include "svam/common.h"
#include <stdint.h>
#include <stdlib.h>

static inline void fuzz_require(int ok)
{
    if (!ok)
        __builtin_trap();
}

/* The fuzz bytes as a stream; past the end it reads zeros. */
typedef struct bytes {
    const uint8_t *p;
    size_t n, at;
} bytes;

static inline unsigned take(bytes *b) { return b->at < b->n ? b->p[b->at++] : 0; }

/* A value in [lo, hi] from 16 bits. */
static inline double take_range(bytes *b, double lo, double hi)
{
    unsigned v = take(b) << 8;
    v |= take(b);
    return lo + (hi - lo) * (double)v / 65535.0;
}

typedef struct counter {
    long live;
} counter;

static inline void *count_malloc(void *user, size_t size)
{
    void *p = malloc(size);
    if (p)
        ((counter *)user)->live++;
    return p;
}

static inline void *count_realloc(void *user, void *ptr, size_t size)
{
    void *p = realloc(ptr, size);
    if (p && !ptr)
        ((counter *)user)->live++;
    return p;
}

static inline void count_free(void *user, void *ptr)
{
    if (ptr)
        ((counter *)user)->live--;
    free(ptr);
}

/* ctx with the counting allocator of live. */
static inline void fuzz_ctx_init(svam_ctx *ctx, counter *live)
{
    svam_ctx_init(ctx);
    ctx->allocator.malloc_fn = count_malloc;
    ctx->allocator.realloc_fn = count_realloc;
    ctx->allocator.free_fn = count_free;
    ctx->allocator.user = live;
}

#endif
