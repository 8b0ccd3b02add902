/* core/block_pool.c — svam_pool, an allocator that keeps freed large blocks for the next
 * request of the same size class (see common.h for why and how to use it).
 * Layout: every block carries a 16-byte header before the caller's pointer: its capacity
 * (the size class for large blocks, the request for small ones) and, while it sits on a
 * free list, the link to the next free block of its class. 16 bytes keep malloc's
 * alignment. Classes: 4 per power of two (m·2^e, m in 4..7), so a class wastes at most 25%
 * of a request; what is never written costs no memory, and what was written before is
 * what the pool is for. */
#include "internal.h"
#include <stdlib.h>

#define POOL_LARGE ((size_t)64 << 10) /* below this: straight to the backing allocator */
#define POOL_CLASSES 256
#define POOL_HEADER 16

typedef struct pool_header {
    size_t cap;                /* bytes the caller may use */
    struct pool_header *next;  /* free list link (only while kept) */
} pool_header;

struct svam_pool {
    svam_allocator backing;    /* all NULL: the C library */
    size_t max_kept;           /* 0: no limit */
    size_t kept_bytes;         /* capacities of the blocks on free lists */
    size_t live_bytes;         /* capacities of the blocks handed out */
    pool_header *free_list[POOL_CLASSES];
};

static void *backing_malloc(const svam_pool *p, size_t n)
{
    return p->backing.malloc_fn ? p->backing.malloc_fn(p->backing.user, n) : malloc(n);
}

static void backing_free(const svam_pool *p, void *ptr)
{
    if (p->backing.free_fn)
        p->backing.free_fn(p->backing.user, ptr);
    else
        free(ptr);
}

/* The class of a large request n (>= POOL_LARGE) and its capacity; -1 when n is too large
 * for the classes (such a block is allocated exactly and never kept). */
static int size_class(size_t n, size_t *cap)
{
    int e = 0, m;
    size_t c;
    while (((n - 1) >> e) >= 8)
        e++;
    /* now (n-1) >> e is in [4, 8): the class m·2^e with m = that + 1 holds n */
    m = (int)(((n - 1) >> e) + 1);
    if (m == 8) {
        m = 4;
        e++;
    }
    if (e >= 60)
        return -1;
    c = (size_t)m << e;
    *cap = c;
    return 4 * e + (m - 4);
}

static void *pool_malloc(void *user, size_t n)
{
    svam_pool *p = (svam_pool *)user;
    pool_header *h;
    size_t cap = n ? n : 1;
    int cls = cap >= POOL_LARGE ? size_class(cap, &cap) : -1; /* sets cap only for a class */
    if (cls >= 0 && cls < POOL_CLASSES && p->free_list[cls]) {
        h = p->free_list[cls];
        p->free_list[cls] = h->next;
        p->kept_bytes -= h->cap;
    } else {
        if (cap > (size_t)-1 - POOL_HEADER)
            return NULL;
        h = (pool_header *)backing_malloc(p, cap + POOL_HEADER);
        if (!h)
            return NULL;
        h->cap = cap;
    }
    h->next = NULL;
    p->live_bytes += h->cap;
    return (char *)h + POOL_HEADER;
}

static pool_header *header_of(void *ptr)
{
    return (pool_header *)(void *)((char *)ptr - POOL_HEADER);
}

static void pool_free(void *user, void *ptr)
{
    svam_pool *p = (svam_pool *)user;
    pool_header *h;
    size_t cap;
    int cls;
    if (!ptr)
        return;
    h = header_of(ptr);
    p->live_bytes -= h->cap;
    cls = h->cap >= POOL_LARGE ? size_class(h->cap, &cap) : -1;
    if (cls >= 0 && cls < POOL_CLASSES && cap == h->cap &&
        (p->max_kept == 0 || p->kept_bytes + h->cap <= p->max_kept)) {
        h->next = p->free_list[cls];
        p->free_list[cls] = h;
        p->kept_bytes += h->cap;
    } else {
        backing_free(p, h);
    }
}

/* Grows within the block's capacity in place; otherwise a new block, the contents copied,
 * the old block freed (kept). On failure the old block is untouched, as C realloc. */
static void *pool_realloc(void *user, void *ptr, size_t n)
{
    pool_header *h;
    void *q;
    if (!ptr)
        return pool_malloc(user, n);
    h = header_of(ptr);
    if (n <= h->cap && (h->cap < POOL_LARGE || n >= h->cap / 2))
        return ptr; /* small blocks are exact: shrinking them keeps the block */
    q = pool_malloc(user, n);
    if (!q)
        return NULL;
    memcpy(q, ptr, n < h->cap ? n : h->cap);
    pool_free(user, ptr);
    return q;
}

svam_status svam_pool_create(const svam_allocator *backing, size_t max_kept_bytes,
                             svam_pool **out)
{
    svam_allocator b;
    svam_pool *p;
    if (!out)
        return SVAM_E_INVALID_ARG;
    *out = NULL;
    memset(&b, 0, sizeof b);
    if (backing)
        b = *backing;
    if ((b.malloc_fn || b.realloc_fn || b.free_fn) && !(b.malloc_fn && b.free_fn))
        return SVAM_E_INVALID_ARG; /* the pool needs the backing's malloc and free */
    p = (svam_pool *)(b.malloc_fn ? b.malloc_fn(b.user, sizeof *p) : malloc(sizeof *p));
    if (!p)
        return SVAM_E_NOMEM;
    memset(p, 0, sizeof *p);
    p->backing = b;
    p->max_kept = max_kept_bytes;
    *out = p;
    return SVAM_OK;
}

svam_allocator svam_pool_allocator(svam_pool *pool)
{
    svam_allocator a;
    a.malloc_fn = pool_malloc;
    a.realloc_fn = pool_realloc;
    a.free_fn = pool_free;
    a.user = pool;
    return a;
}

void svam_pool_trim(svam_pool *pool)
{
    int c;
    if (!pool)
        return;
    for (c = 0; c < POOL_CLASSES; c++)
        while (pool->free_list[c]) {
            pool_header *h = pool->free_list[c];
            pool->free_list[c] = h->next;
            backing_free(pool, h);
        }
    pool->kept_bytes = 0;
}

void svam_pool_stats(const svam_pool *pool, size_t *live_bytes, size_t *kept_bytes)
{
    if (live_bytes)
        *live_bytes = pool ? pool->live_bytes : 0;
    if (kept_bytes)
        *kept_bytes = pool ? pool->kept_bytes : 0;
}

void svam_pool_destroy(svam_pool *pool)
{
    svam_allocator b;
    if (!pool)
        return;
    svam_pool_trim(pool);
    b = pool->backing;
    if (b.free_fn)
        b.free_fn(b.user, pool);
    else
        free(pool);
}
