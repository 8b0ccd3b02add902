/* tet/internal.h — what the C side of the TetGen shim shares between its files and with
 * the one C++ file (tetgen_shim.cpp). Not installed; symbols are svam__*. */
#ifndef SVAM_TET_INTERNAL_H
#define SVAM_TET_INTERNAL_H

#include "svam/common.h"
#include "svam/tet.h"
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Input handed to TetGen: the PLC (or bare points when T == NULL), already validated
 * and with counts that fit TetGen's int. */
typedef struct svam__tg_input {
    const double *V;
    int nv;
    const uint32_t *T;   /* #nt×3, NULL for a plain Delaunay */
    int nt;
    const int32_t *marker; /* #nt or NULL */
    const double *holes;
    int nholes;
    const double *regions;
    int nregions;
} svam__tg_input;

/* TetGen's output, borrowed: valid only during the sink call. Counts are TetGen's. */
typedef struct svam__tg_view {
    const double *V;       /* #nv×3 */
    const int *T;          /* #nt×4 */
    const double *attr;    /* #nt region attributes or NULL */
    const int *N;          /* #nt×4 neighbours (-n: N[4t+i] across the face opposite
                              corner i, -1 = none) or NULL */
    const int *F;          /* #nf×3 */
    const int *fmarker;    /* #nf or NULL */
    long nv, nt, nf;
} svam__tg_view;

/* Receives TetGen's result; returns 0 when it kept it, nonzero to fail the run. */
typedef int (*svam__tg_sink)(void *user, const svam__tg_view *view);

enum {
    SVAM__TG_OK = 0,
    SVAM__TG_ERROR = 1,    /* TetGen reported an error (message written) */
    SVAM__TG_NOMEM = 2,    /* std::bad_alloc while building or running */
    SVAM__TG_SINK = 3,     /* the sink refused the result */
    SVAM__TG_NOTETGEN = 4  /* built without TetGen */
};

/* Run tetrahedralize(switches, in, out) and pass the output to sink. Never throws;
 * writes a one-line reason into msg[msgsize] on failure. (tetgen_shim.cpp) */
int svam__tetgen_run(const svam__tg_input *in, const char *switches, svam__tg_sink sink,
                     void *user, char *msg, size_t msgsize);

#ifdef __cplusplus
}
#endif

#ifndef __cplusplus
/* ---- C side only -------------------------------------------------------------- */

/* A TetGen result copied into ctx-allocated arrays, as TetGen numbers them. */
typedef struct svam__tg_raw {
    double *V;
    int32_t *T;
    double *attr;   /* may be NULL */
    int32_t *N;     /* #nt×4 as TetGen gives it (-1 = no neighbour); may be NULL */
    int32_t *F;
    int32_t *fmarker; /* may be NULL */
    size_t nv, nt, nf;
} svam__tg_raw;

void svam__tg_raw_free(svam_ctx *ctx, svam__tg_raw *r);
/* Allocate r's arrays for the counts already in r (attr/N/fmarker when the flags say). */
svam_status svam__tg_raw_alloc(svam_ctx *ctx, svam__tg_raw *r, int has_attr, int has_neighbors,
                               int has_fmarker);

/* Orient every listed face out of its tet with the smallest (region, index) (for a
 * boundary face: out of the domain), first swapping in the flipped pair for two listed
 * faces that a late 2-2 flip of TetGen replaced in its tets (tet.c). region: #nt. When a
 * face is in no tet and where is not NULL, where (3 doubles) gets its centroid. */
svam_status svam__tet_orient_faces(svam_ctx *ctx, svam__tg_raw *r, const int32_t *region,
                                   double *where);

/* How to run TetGen (tet_run.c). */
typedef struct svam__tg_job {
    const svam__tg_input *in;
    const char *switches; /* without Q: the in-process run adds it */
    int isolate;
    double max_seconds;
    size_t max_tets;   /* a larger result is refused with SVAM_E_LIMIT */
    int debug_fault;
    size_t max_memory_mb; /* 0: no address-space limit for the child */
    const char *what;  /* "a PLC of 8 vertices and 12 facets", for messages */
} svam__tg_job;

/* Run the job (in a child when job->isolate) and copy the result into *raw. */
svam_status svam__tg_execute(svam_ctx *ctx, const svam__tg_job *job, svam__tg_raw *raw);

/* Validation (tet_check.c). Each writes a message naming the defect. */
svam_status svam__tet_check_points(svam_ctx *ctx, const double *V, size_t nv, const char *what);
svam_status svam__tet_check_plc(svam_ctx *ctx, const svam_plc *plc, int self_intersections);
/* TetGen's neighbour table N (#nt×4, T's indices in range): every entry names a tet or
 * is UINT32_MAX, and every named neighbour names t back across a face with the same
 * three vertices. SVAM_E_TETGEN otherwise. */
svam_status svam__tet_check_neighbors(svam_ctx *ctx, const uint32_t *T, const uint32_t *N, size_t nt);
/* The size of one facet's name in svam__tet_where's text. */
#define SVAM__TET_NAME_SIZE 160
/* Where a PLC that TetGen failed on is in trouble, as text "near (x, y, z), ..." into
 * buf (empty when nothing can be said): on the facet nearest to point (a place TetGen's
 * output gave) or, with point NULL, the PLC's tightest place (tet_where.c). Facets are
 * named by o->describe_facet when set. ctx->message is kept. */
void svam__tet_where(svam_ctx *ctx, const svam_plc *plc, const svam_tet_options *o,
                     const double *point, char *buf, size_t size);
/* Index (0..3) in tet q of the vertex not in face f (3 ids), or 4 if f is not a face of q. */
int svam__tet_opposite(const uint32_t *q, const uint32_t *f);
#endif

#endif
