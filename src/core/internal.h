/* core/internal.h — helpers every svam module uses internally: allocation through the
 * context, error reporting, growable arrays. Not installed; symbols are svam__*. */
#ifndef SVAM_CORE_INTERNAL_H
#define SVAM_CORE_INTERNAL_H

#include "svam/common.h"
#include <stddef.h>
#include <string.h>

#if defined(__GNUC__)
#define SVAM__PRINTF(a, b) __attribute__((format(printf, a, b)))
#define SVAM__UNUSED __attribute__((unused))
#define SVAM__NOINLINE __attribute__((noinline))
#else
#define SVAM__PRINTF(a, b)
#define SVAM__UNUSED
#define SVAM__NOINLINE
#endif

/* Allocation through ctx's allocator. They return NULL on failure and on overflow
 * of n*size, and do NOT write a message (use svam__nomem for that). Size 0 allocates
 * one byte so that NULL always means failure. */
void *svam__malloc(svam_ctx *ctx, size_t size);
void *svam__calloc(svam_ctx *ctx, size_t n, size_t size);      /* zeroed */
void *svam__malloc_array(svam_ctx *ctx, size_t n, size_t size); /* overflow-checked */
/* Resize to n*size bytes; on failure the old block is untouched and NULL is returned. */
void *svam__realloc_array(svam_ctx *ctx, void *ptr, size_t n, size_t size);
void svam__free(svam_ctx *ctx, void *ptr);

/* SVAM_E_INVALID_ARG (with a message) when ctx is one the library refuses (common.h: a
 * struct_size other than sizeof(svam_ctx), a partly filled allocator), else SVAM_OK.
 * svam__malloc and svam__realloc_array refuse to allocate through such a context, and
 * svam__fail turns the resulting SVAM_E_NOMEM into this status, so every call that
 * allocates refuses it; entry points that may not allocate call this first. */
svam_status svam__ctx_check(svam_ctx *ctx);
/* The one struct_size rule of options structs (common.h): SVAM_OK for opt NULL or for
 * a struct whose struct_size (its first member) is size, this library's sizeof; else
 * SVAM_E_INVALID_ARG naming the struct type `name` (whose _init the message points to). */
svam_status svam__options_check(svam_ctx *ctx, const void *opt, size_t size, const char *name);
/* Write a formatted message into ctx->message and return status. */
svam_status svam__fail(svam_ctx *ctx, svam_status status, const char *fmt, ...)
    SVAM__PRINTF(3, 4);
/* Shorthand: SVAM_E_NOMEM with "out of memory (<what>)". */
svam_status svam__nomem(svam_ctx *ctx, const char *what);
/* Prefix the current message with "<prefix>: " (e.g. the file name). Returns status. */
svam_status svam__prefix(svam_ctx *ctx, svam_status status, const char *fmt, ...)
    SVAM__PRINTF(3, 4);
/* Log through ctx->log if set. */
void svam__log(svam_ctx *ctx, int level, const char *fmt, ...) SVAM__PRINTF(3, 4);
/* Report progress; returns SVAM_E_CANCELLED (with message) if the callback asks to stop. */
svam_status svam__progress(svam_ctx *ctx, const char *stage, double fraction);

/* The low 21 bits of x spread to every third bit (bit i to bit 3i): one coordinate of a
 * 63-bit Morton or Hilbert key (geom's BVH build, voronoi's insertion order, fem's
 * unknown numbering). */
static inline uint64_t svam__spread3(uint64_t x)
{
    x &= 0x1FFFFFu;
    x = (x | x << 32) & 0x1F00000000FFFFull;
    x = (x | x << 16) & 0x1F0000FF0000FFull;
    x = (x | x << 8) & 0x100F00F00F00F00Full;
    x = (x | x << 4) & 0x10C30C30C30C30C3ull;
    x = (x | x << 2) & 0x1249249249249249ull;
    return x;
}

/* n = (b - a) × (c - a) in doubles (twice the area vector; not normalised): geom's
 * repairs, io's STL facet normals and voronoi's clean share this one rounding. */
static inline void svam__tri_cross(const double *a, const double *b, const double *c,
                                   double n[3])
{
    double u[3], v[3];
    int k;
    for (k = 0; k < 3; k++) {
        u[k] = b[k] - a[k];
        v[k] = c[k] - a[k];
    }
    n[0] = u[1] * v[2] - u[2] * v[1];
    n[1] = u[2] * v[0] - u[0] * v[2];
    n[2] = u[0] * v[1] - u[1] * v[0];
}

/* Growable array of fixed-size elements. */
typedef struct svam__vec {
    void *data;
    size_t len;      /* elements in use */
    size_t cap;      /* elements allocated */
    size_t elem;     /* bytes per element */
} svam__vec;

void svam__vec_init(svam__vec *v, size_t elem_size);
/* Make room for at least n elements in total. */
svam_status svam__vec_reserve(svam_ctx *ctx, svam__vec *v, size_t n);
/* Append count elements copied from src (src may be NULL: zero-filled). */
svam_status svam__vec_push(svam_ctx *ctx, svam__vec *v, const void *src, size_t count);
void svam__vec_free(svam_ctx *ctx, svam__vec *v);
/* Hand the buffer to the caller (shrunk to len, may be NULL when len == 0). */
void *svam__vec_release(svam__vec *v);

#define SVAM__VEC_AT(v, type, i) (((type *)(v)->data)[i])

#endif
