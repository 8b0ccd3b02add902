/* svam/limits.c — the user's time and memory bounds for svam_generate (max_seconds,
 * max_memory_mb): a wall-clock budget checked at every progress point, and a peak-memory
 * estimate made before each heavy stage from the sizes known then.
 *
 * The memory model counts svam's own heap (and the TetGen child's growth), in bytes per
 * item, measured on the demo circuit with a counting allocator (peak per stage over
 * 1.5k..35k sites, 50k..200k tets, 15k..800k material triangles) and rounded up:
 *   cells (Delaunay, Voronoi cells, cleaning)   1.3..1.9 KiB per site   -> 1536 B
 *   TetGen child + the mesh it sends back       about 280 B per tet      -> 320 B
 *   FEM and layers                              70..130 B per tet        -> 160 B
 *   clipping (exact Booleans)                   about 400 B per material triangle
 * It is an estimate for refusing hopeless runs early, not an accounting: an allocation
 * beyond it still ends as SVAM_E_NOMEM, never as a crash. */
#define _XOPEN_SOURCE 700
#include "svam/limits.h"
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <time.h>
#include <unistd.h>

#define BYTES_PER_SITE 1536.0
#define BYTES_PER_TETGEN_TET 320.0
#define BYTES_PER_TET 160.0
#define BYTES_PER_MATERIAL_TRIANGLE 400.0
#define MIB 1048576.0

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

svam_status svam__limits_check_options(svam_ctx *ctx, const svam_options *o)
{
    if (!(isfinite(o->max_seconds) && o->max_seconds >= 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "max_seconds must be >= 0 (0 = no time limit; got %g)", o->max_seconds);
    if (o->max_memory_mb > (size_t)1 << 40)
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "max_memory_mb must be at most 2^40 (0 = no memory limit; got %lu)",
                          (unsigned long)o->max_memory_mb);
    return SVAM_OK;
}

/* The progress callback of svam_generate's own copy of the context (never the caller's):
 * the deadline first, then the caller's own callback (which may still cancel). */
static int limits_progress(void *user, const char *stage, double fraction)
{
    svam__limits *L = (svam__limits *)user;
    if (L->max_seconds > 0) {
        double t = now_seconds() - L->start;
        if (t > L->max_seconds) {
            L->late_stage = stage, L->late_elapsed = t;
            return 1;
        }
    }
    return L->user_fn ? L->user_fn(L->user_data, stage, fraction) : 0;
}

void svam__limits_begin(svam__limits *L, svam_ctx *ctx, const svam_options *o)
{
    memset(L, 0, sizeof *L);
    L->ctx = ctx;
    L->start = now_seconds();
    L->max_seconds = o->max_seconds;
    L->max_memory_mb = o->max_memory_mb;
    L->user_fn = ctx->progress;
    L->user_data = ctx->progress_user;
    if (L->max_seconds > 0) {
        ctx->progress = limits_progress;
        ctx->progress_user = L;
    }
}

static svam_status time_limit_reached(svam__limits *L, const char *stage, double elapsed)
{
    return svam__fail(L->ctx, SVAM_E_LIMIT,
                      "time limit (max_seconds) of %g s reached during %s, after %.3g s",
                      L->max_seconds, stage, elapsed);
}

svam_status svam__limits_end(svam__limits *L, svam_status st)
{
    if (st == SVAM_E_CANCELLED && L->late_stage)
        return time_limit_reached(L, L->late_stage, L->late_elapsed);
    return st;
}

static double budget_bytes(const svam__limits *L) { return (double)L->max_memory_mb * MIB; }

static svam_status memory_limit(const svam__limits *L, const char *stage, double bytes,
                                const char *what)
{
    return svam__fail(L->ctx, SVAM_E_LIMIT,
                      "memory limit (max_memory_mb) of %lu MiB: %s would need about %.0f MiB "
                      "for %s",
                      (unsigned long)L->max_memory_mb, stage, ceil(bytes / MIB), what);
}

size_t svam__limits_max_sites(svam__limits *L, size_t built_in)
{
    double fit;
    L->sites_capped = 0;
    if (!L->max_memory_mb)
        return built_in;
    fit = floor(budget_bytes(L) / BYTES_PER_SITE);
    if (fit >= (double)built_in)
        return built_in;
    L->sites_capped = 1;
    return fit < 1 ? 1 : (size_t)fit; /* 0 would mean "the default" */
}

svam_status svam__limits_after_cells(svam__limits *L, svam_status st)
{
    if (st != SVAM_E_LIMIT || !L->sites_capped)
        return st;
    return svam__prefix(L->ctx, st,
                        "memory limit (max_memory_mb) of %lu MiB, at %.1f KiB per site",
                        (unsigned long)L->max_memory_mb, BYTES_PER_SITE / 1024.0);
}

/* The caller's address space now, MiB (Linux; 0 where /proc is missing). */
static size_t address_space_mb(void)
{
    char buf[64];
    ssize_t got;
    size_t pages = 0;
    long page = sysconf(_SC_PAGESIZE);
    int fd = open("/proc/self/statm", O_RDONLY), i;
    if (fd < 0)
        return 0;
    got = read(fd, buf, sizeof buf - 1);
    close(fd);
    for (i = 0; i < got && buf[i] >= '0' && buf[i] <= '9'; i++)
        pages = 10 * pages + (size_t)(buf[i] - '0');
    return page > 0 ? (size_t)((double)pages * (double)page / MIB) : 0;
}

/* The box minus the components: what TetGen fills. */
static double domain_volume(const double box[6], const svam_input *comps, size_t n)
{
    double v = (box[3] - box[0]) * (box[4] - box[1]) * (box[5] - box[2]);
    size_t c;
    for (c = 0; c < n; c++)
        v -= svam_mesh_volume(comps[c].mesh);
    return v;
}

svam_status svam__limits_before_tetgen(svam__limits *L, const double box[6],
                                       const svam_input *comps, size_t n, svam_tet_options *to)
{
    L->tets_capped = 0;
    if (L->max_seconds > 0) {
        double left = L->max_seconds - (now_seconds() - L->start);
        if (left <= 0)
            return time_limit_reached(L, "tetgen", now_seconds() - L->start);
        if (to->max_seconds <= 0 || left < to->max_seconds)
            to->max_seconds = left;
    }
    if (L->max_memory_mb) {
        /* Every tet is at most max_volume: the domain needs at least this many. */
        double vol = domain_volume(box, comps, n);
        double least = to->max_volume > 0 ? vol / to->max_volume : 0;
        double fit = floor(budget_bytes(L) / BYTES_PER_TETGEN_TET);
        size_t user = to->max_tets ? to->max_tets : SVAM_TET_DEFAULT_MAX_TETS;
        if (least * BYTES_PER_TETGEN_TET > budget_bytes(L)) {
            char what[160];
            snprintf(what, sizeof what,
                     "at least %.0f tets (domain volume %.4g / largest tet volume %.4g)", least, vol,
                     to->max_volume);
            return memory_limit(L, "the tet mesh", least * BYTES_PER_TETGEN_TET, what);
        }
        if (fit < (double)user) {
            to->max_tets = fit < 1 ? 1 : (size_t)fit;
            L->tets_capped = 1;
        }
        /* The child inherits the caller's address space: allow it the budget on top. */
        to->max_memory_mb = address_space_mb() + L->max_memory_mb;
    }
    return SVAM_OK;
}

svam_status svam__limits_after_tetgen(svam__limits *L, svam_status st, size_t tets)
{
    double elapsed = now_seconds() - L->start;
    if (st == SVAM_E_LIMIT && L->max_seconds > 0 && elapsed >= L->max_seconds)
        return time_limit_reached(L, "tetgen", elapsed);
    /* TetGen stopped at the tet cap made from the budget, or ran out of the address
     * space allowed to its child (its message then says "limited to"). */
    if (st == SVAM_E_LIMIT && L->max_memory_mb &&
        (L->tets_capped || strstr(L->ctx->message, "limited to")))
        return svam__prefix(L->ctx, st,
                            "memory limit (max_memory_mb) of %lu MiB (at most %lu tets fit)",
                            (unsigned long)L->max_memory_mb,
                            (unsigned long)(budget_bytes(L) / BYTES_PER_TETGEN_TET));
    if (st || !L->max_memory_mb || (double)tets * BYTES_PER_TET <= budget_bytes(L))
        return st;
    {
        char what[64];
        snprintf(what, sizeof what, "%lu tets", (unsigned long)tets);
        return memory_limit(L, "the field and the layers", (double)tets * BYTES_PER_TET, what);
    }
}

svam_status svam__limits_before_clip(svam__limits *L, size_t tets, size_t triangles)
{
    double need = (double)tets * BYTES_PER_TET + (double)triangles * BYTES_PER_MATERIAL_TRIANGLE;
    char what[96];
    if (!L->max_memory_mb || need <= budget_bytes(L))
        return SVAM_OK;
    snprintf(what, sizeof what, "%lu material triangles and %lu tets", (unsigned long)triangles,
             (unsigned long)tets);
    return memory_limit(L, "clipping to the outline", need, what);
}
