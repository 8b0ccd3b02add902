/* geom/round_internal.h — the state shared by the float rounding (round.c) and the
 * separation of touching sheets (round_sheets.c). Not installed. */
#ifndef SVAM_GEOM_ROUND_INTERNAL_H
#define SVAM_GEOM_ROUND_INTERNAL_H

#include "geom/internal.h"

typedef struct rmesh {
    uint32_t *T;    /* #nt×3 global vertex ids, rewritten through the collapses */
    size_t nt;
    uint32_t *off;  /* #ng+1 vertex -> incident triangles (rebuilt every pass) */
    uint32_t *inc;
} rmesh;

typedef struct rstate {
    svam_ctx *ctx;
    size_t n, ng;
    size_t cap;       /* capacity of P, alias and mark in vertices (>= ng) */
    rmesh *m;
    double *P;        /* #ng×3 float-exact positions */
    double *P0;       /* #ng0×3 the exact positions before the rounding */
    size_t ng0;       /* vertices of the weld (the ones split off later come after) */
    size_t nudged;    /* vertices moved to a neighbouring float point */
    uint32_t *alias;  /* #ng union-find parent: a collapsed vertex points at its survivor */
    uint32_t *mark;   /* #ng pass stamp: a vertex touched by a collapse in this pass */
    double max_disp;  /* largest mean surface displacement a collapse may make: 1e-5 of
                         the bounding box diagonal (0.5 µm on a 50 mm circuit) */
    int to_float;     /* 1: positions are rounded to float32; 0: kept as doubles */
} rstate;

/* Union-find root of v through S->alias (path halving). */
uint32_t svam__round_root(uint32_t *alias, uint32_t v);
/* Map every triangle of m through S->alias and drop the ones that repeat a vertex. */
void svam__round_compact(rstate *S, rmesh *m);
/* Rebuild m's vertex -> triangle incidence over the S->ng global vertices. */
svam_status svam__round_incidence(rstate *S, rmesh *m);
/* 1 if triangle f (3 global ids) has vertex v. */
int svam__round_tri_has(const uint32_t *f, uint32_t v);
/* n = (b - a) x (c - a), not normalised. */
void svam__round_tri_normal(const double *a, const double *b, const double *c, double n[3]);
/* Room for one more global vertex (P, alias, mark grown to S->cap). */
svam_status svam__round_grow(rstate *S);

/* Sheets touching at single points get vertices of their own (round_sheets.c);
 * *separated counts the moved sheets. */
svam_status svam__round_separate_point_sheets(rstate *S, size_t *separated);

/* Sheets touching along edges (round_sheets.c). Before the triangles are compacted, while
 * corner i of S->m[k] is still corner i of meshes[k]: copies of one input vertex position
 * in one mesh, where that mesh has an edge used more than twice, become separate global
 * vertices (recorded in splits, an svam__vec of the internal record, in id order). */
svam_status svam__round_split_edge_contacts(rstate *S, const svam_mesh *meshes,
                                            svam__vec *splits);
/* Then each split copy moves a few steps into its own solid where that is safe (tested
 * exactly); *moved counts them. */
svam_status svam__round_move_edge_copies(rstate *S, svam__vec *splits, size_t *moved);
void svam__round_splits_init(svam__vec *splits);

#endif
