/* svam/limits.h — the user's time and memory bounds of svam_generate (limits.c). Each
 * check returns SVAM_E_LIMIT with a message naming the limit and the figure reached. */
#ifndef SVAM_PIPELINE_LIMITS_H
#define SVAM_PIPELINE_LIMITS_H
#include "svam/svam.h"
#include "core/internal.h"

typedef struct svam__limits {
    svam_ctx *ctx;
    svam_progress_fn user_fn; /* the caller's progress callback, called after the deadline */
    void *user_data;
    double start, max_seconds;
    size_t max_memory_mb;
    const char *late_stage;   /* the progress point that found the time up, or NULL */
    double late_elapsed;
    int sites_capped, tets_capped; /* the budget, not a built-in limit, set the cap */
} svam__limits;

/* max_seconds finite and >= 0, max_memory_mb at most 2^40. */
svam_status svam__limits_check_options(svam_ctx *ctx, const svam_options *o);
/* Start the clock; with a time limit, route ctx's progress through the deadline check.
 * ctx is svam_generate's own copy of the caller's context, never the caller's. */
void svam__limits_begin(svam__limits *L, svam_ctx *ctx, const svam_options *o);
/* st, except that a cancel that came from the deadline becomes SVAM_E_LIMIT. */
svam_status svam__limits_end(svam__limits *L, svam_status st);
/* The cells' max_sites: built_in, or fewer when the budget holds fewer sites. */
size_t svam__limits_max_sites(svam__limits *L, size_t built_in);
/* The cells' status, its SVAM_E_LIMIT explained when the budget set the site cap. */
svam_status svam__limits_after_cells(svam__limits *L, svam_status st);
/* Refuse when (box[6] minus the #n components) / to->max_volume tets cannot fit;
 * otherwise bound TetGen by what is left of the time, by the tets the budget holds and,
 * in its child, by the budget of address space on top of the caller's. */
svam_status svam__limits_before_tetgen(svam__limits *L, const double box[6],
                                       const svam_input *comps, size_t n, svam_tet_options *to);
/* TetGen's status, its limits explained; then refuse when the field and the layers of
 * tets tets cannot fit. */
svam_status svam__limits_after_tetgen(svam__limits *L, svam_status st, size_t tets);
/* Refuse when clipping triangles material triangles (both solids) cannot fit. */
svam_status svam__limits_before_clip(svam__limits *L, size_t tets, size_t triangles);
#endif
