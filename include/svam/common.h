/* svam/common.h — status codes, the context (allocator, callbacks, last error) and the
 * plain mesh types every module shares.
 *
 * Conventions used by every svam header:
 *   - Every fallible function returns svam_status (0 = SVAM_OK). On failure it writes a
 *     one-line message into ctx->message naming the defect and, where there is one, the
 *     file and the element, and it leaves its outputs empty (zeroed) and leaks nothing.
 *   - Arrays are flat and documented by shape: "#V×3 doubles" is V[3*i+k].
 *   - Arrays a function returns are allocated through ctx's allocator and owned by the
 *     caller, who releases them with the matching svam_*_free(ctx, ...) call using the
 *     SAME ctx (or one with the same allocator).
 *   - The library never prints, never calls exit()/abort(), and has no global mutable
 *     state: separate contexts may be used from separate threads at the same time. One
 *     context must not be used by two threads at once. A call never changes the caller's
 *     fields of the context (allocator, callbacks and their user pointers). Read
 *     ctx->message after a failure: a call that succeeds may leave there the text of a
 *     failure it recovered from (svam_generate leaves the message as it found it).
 *   - Options structs (svam_options, svam_*_options, svam_render_style) begin with
 *     size_t struct_size, which their _init function sets to sizeof the struct. One rule
 *     for all of them: a function accepts NULL (every option at its default) or a struct
 *     whose struct_size is exactly sizeof that struct in this library's header; anything
 *     else (0: a struct not made by _init; smaller or larger: a struct from another
 *     version's header) is refused with SVAM_E_INVALID_ARG naming the struct. So: call
 *     _init, then set the fields you need.
 */
#ifndef SVAM_COMMON_H
#define SVAM_COMMON_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SVAM_VERSION_MAJOR 0
#define SVAM_VERSION_MINOR 1
#define SVAM_VERSION_PATCH 0
#define SVAM_VERSION_STRING "0.1.0"

/* Runtime version, "MAJOR.MINOR.PATCH"; equals SVAM_VERSION_STRING of the build. */
const char *svam_version(void);

typedef enum svam_status {
    SVAM_OK = 0,
    SVAM_E_NOMEM = 1,        /* an allocation failed; nothing was leaked */
    SVAM_E_INVALID_ARG = 2,  /* a parameter or option is out of range (NaN, 0 layers, ...) */
    SVAM_E_IO = 3,           /* a file could not be opened, read or written */
    SVAM_E_PARSE = 4,        /* a file is not a valid mesh file (truncated, bad number...) */
    SVAM_E_BAD_MESH = 5,     /* a mesh is open, non-manifold, self-intersecting, inverted */
    SVAM_E_GEOMETRY = 6,     /* the scene cannot be handled (components overlap, too close) */
    SVAM_E_TETGEN = 7,       /* the tetrahedral mesher failed or crashed (isolated) */
    SVAM_E_NOT_CONVERGED = 8,/* an iterative solver did not reach its tolerance */
    SVAM_E_CANCELLED = 9,    /* the progress callback asked to stop */
    SVAM_E_LIMIT = 10,       /* a user-set or built-in size/memory limit would be exceeded */
    SVAM_E_UNSUPPORTED = 11, /* the feature is not available in this build */
    SVAM_E_INTERNAL = 12     /* an invariant check failed: a bug in svam, please report */
} svam_status;

/* Short constant name of a status ("SVAM_E_NOMEM"); never NULL. */
const char *svam_status_name(svam_status s);

/* Caller-supplied allocator: all three functions set, or all three NULL (the C library).
 * A partly filled one is refused: every call that allocates through such a context
 * returns SVAM_E_INVALID_ARG, and svam never calls a NULL member.
 * realloc(p, n) must behave like C realloc, including p == NULL.
 * free(NULL) must be harmless.
 * On Linux, every block of 4 MiB or more that svam allocates or grows (with either
 * allocator) is advised as a candidate for transparent huge pages (madvise MADV_HUGEPAGE)
 * before svam first writes it: one page fault per 2 MiB instead of per 4 KiB, which on
 * virtual machines is a large part of a Boolean's or a solve's time. Advice only: memory
 * that is not anonymous ignores it, and no result depends on it. */
typedef struct svam_allocator {
    void *(*malloc_fn)(void *user, size_t size);
    void *(*realloc_fn)(void *user, void *ptr, size_t size);
    void (*free_fn)(void *user, void *ptr);
    void *user;
} svam_allocator;

/* Progress: stage is a short constant name ("delaunay", "fem", ...), fraction in [0,1].
 * Return nonzero to cancel: the running call then returns SVAM_E_CANCELLED promptly,
 * frees what it allocated and writes nothing. */
typedef int (*svam_progress_fn)(void *user, const char *stage, double fraction);

/* Diagnostics that are not errors (repairs made, warnings). level: 0 info, 1 warning. */
typedef void (*svam_log_fn)(void *user, int level, const char *text);

#define SVAM_MESSAGE_SIZE 512

/* A context whose struct_size is not sizeof(svam_ctx) (one not made by svam_ctx_init)
 * is refused like a partly filled allocator: SVAM_E_INVALID_ARG. */
typedef struct svam_ctx {
    size_t struct_size;          /* = sizeof(svam_ctx); set by svam_ctx_init */
    svam_allocator allocator;    /* all NULL = malloc/realloc/free */
    svam_progress_fn progress;   /* optional */
    void *progress_user;
    svam_log_fn log;             /* optional */
    void *log_user;
    char message[SVAM_MESSAGE_SIZE]; /* last error message ("" when none) */
} svam_ctx;

/* Zero a context and set struct_size: malloc allocator, no callbacks. */
void svam_ctx_init(svam_ctx *ctx);

/* ---- svam_pool: an allocator for a run of calls --------------------------------------
 * One Boolean or pipeline run allocates and frees tens of MB of scratch. The C library
 * gives much of it back to the system at free, so the next call pays again for fresh
 * pages (a fault and a zeroing per 4 KiB page; on virtual machines about a third of a
 * Boolean's time). A pool keeps the freed blocks of 64 KiB or more, by size class, and
 * hands them out again. For callers that run many operations in one process:
 *
 *   svam_pool *pool;
 *   if (svam_pool_create(NULL, 0, &pool) == SVAM_OK) {
 *       ctx.allocator = svam_pool_allocator(pool);
 *       ... svam calls; free their results through ctx ...
 *       svam_pool_destroy(pool);
 *   }
 *
 * backing: the allocator the pool takes memory from (NULL: the C library; otherwise its
 * malloc_fn and free_fn are needed, realloc_fn is not used). max_kept_bytes: the most
 * bytes of free blocks the pool keeps (0: no limit); beyond it freed blocks go back to the
 * backing allocator. Large requests are rounded up to one of 4 classes per power of two
 * (at most 25% more, of which the unwritten part costs no memory); smaller ones pass
 * through. A kept block serves only requests of its own class, so a pool can hold more
 * than malloc would (Boolean bench (b): 248 MB peak against 145 MB): max_kept_bytes caps
 * that. Every block carries a 16-byte header, so a block must be freed through the pool
 * it came from (through the ctx, as for any svam result), and before svam_pool_destroy.
 * Not thread-safe: one pool per thread, as one ctx per thread (svam's own worker threads
 * never allocate).
 * svam_pool_create: SVAM_OK; SVAM_E_INVALID_ARG (out NULL, or a backing allocator without
 * malloc_fn or free_fn); SVAM_E_NOMEM. */
typedef struct svam_pool svam_pool;
svam_status svam_pool_create(const svam_allocator *backing, size_t max_kept_bytes,
                             svam_pool **out);
/* The allocator to put in ctx->allocator (it refers to pool, which must outlive its use). */
svam_allocator svam_pool_allocator(svam_pool *pool);
/* Give every kept block back to the backing allocator (blocks in use stay). NULL-safe. */
void svam_pool_trim(svam_pool *pool);
/* Capacities of the blocks handed out and not freed, and of the kept free blocks. */
void svam_pool_stats(const svam_pool *pool, size_t *live_bytes, size_t *kept_bytes);
/* Trim and free the pool itself. NULL-safe. */
void svam_pool_destroy(svam_pool *pool);

/* Indexed triangle mesh. Triangles are counter-clockwise seen from outside
 * (right-hand normal points out of the solid).
 *   V: #nv×3 doubles, T: #nt×3 uint32 (0-based vertex indices).
 * Both arrays are owned by whoever filled the struct; svam functions that return a
 * mesh allocate them with ctx's allocator; release with svam_mesh_free. */
typedef struct svam_mesh {
    double *V;
    uint32_t *T;
    size_t nv;
    size_t nt;
} svam_mesh;

/* Free V and T through ctx's allocator and zero the struct. NULL-safe. */
void svam_mesh_free(svam_ctx *ctx, svam_mesh *m);

/* Deep copy src into *dst (dst's previous arrays are not freed). */
svam_status svam_mesh_copy(svam_ctx *ctx, const svam_mesh *src, svam_mesh *dst);

/* Tetrahedral mesh.
 *   V: #nv×3 doubles; T: #nt×4 uint32, positively oriented: det[b−a, c−a, d−a] > 0 for tet
 *   (a,b,c,d) (the sign convention of svam_orient3d in predicates.h);
 *   region: #nt int32 region attribute (may be NULL);
 *   F: #nf×3 uint32 boundary / marked faces, fmarker: #nf int32 (both may be NULL);
 *   N: #nt×4 uint32 face adjacency (may be NULL): N[4t+i] is the tet across the face of
 *   tet t opposite its vertex i, or UINT32_MAX (= SVAM_LAYERS_NO_TET) where no tet is.
 *   The mesher fills it; whoever changes T or the tet order must update or drop it.
 * Owned like svam_mesh; release with svam_tetmesh_free. */
typedef struct svam_tetmesh {
    double *V;
    uint32_t *T;
    int32_t *region;
    uint32_t *F;
    int32_t *fmarker;
    size_t nv;
    size_t nt;
    size_t nf;
    uint32_t *N;
} svam_tetmesh;

void svam_tetmesh_free(svam_ctx *ctx, svam_tetmesh *m);

#ifdef __cplusplus
}
#endif
#endif
