/* voronoi/clean_out.c — the result of the clean: the surviving triangles and vertices
 * renumbered, the per-cell triangle lists with their exactly summed volumes, and the
 * edge-length statistics of the report. */
#include "voronoi/internal.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- edge statistics ------------------------------------------------------------------ */

static int cmp_u64(const void *x, const void *y)
{
    uint64_t a = *(const uint64_t *)x, b = *(const uint64_t *)y;
    return a < b ? -1 : a > b;
}

/* Smallest edge length and the number of distinct edges shorter than delta. */
svam_status svam__clean_edge_stats(svam_ctx *ctx, const double *V, const uint32_t *T, size_t nt,
                              double delta, double *min_len, size_t *nshort)
{
    svam__vec sh;
    size_t t, i, n = 0;
    int k;
    double m = HUGE_VAL;
    svam__vec_init(&sh, sizeof(uint64_t));
    for (t = 0; t < nt; t++)
        for (k = 0; k < 3; k++) {
            uint32_t u = T[3 * t + k], v = T[3 * t + (k + 1) % 3];
            double l = cl_dist(V + 3 * (size_t)u, V + 3 * (size_t)v);
            m = l < m ? l : m;
            if (l < delta) {
                uint64_t key = u < v ? ((uint64_t)u << 32 | v) : ((uint64_t)v << 32 | u);
                if (svam__vec_push(ctx, &sh, &key, 1)) {
                    svam__vec_free(ctx, &sh);
                    return svam__nomem(ctx, "clean edge statistics");
                }
            }
        }
    if (sh.len)
        qsort(sh.data, sh.len, sizeof(uint64_t), cmp_u64);
    for (i = 0; i < sh.len; i++)
        n += i == 0 || SVAM__VEC_AT(&sh, uint64_t, i) != SVAM__VEC_AT(&sh, uint64_t, i - 1);
    svam__vec_free(ctx, &sh);
    *min_len = m;
    *nshort = n;
    return SVAM_OK;
}

/* ---- compaction and the cell lists --------------------------------------------------- */

void svam__clean_out_free(svam_ctx *ctx, cl_out *o)
{
    svam__free(ctx, o->V), svam__free(ctx, o->T), svam__free(ctx, o->label);
    svam__free(ctx, o->cell_first), svam__free(ctx, o->cell_tris);
    svam__free(ctx, o->cell_flip), svam__free(ctx, o->cell_volume);
    memset(o, 0, sizeof *o);
}

static svam_status build_cells(svam_ctx *ctx, size_t ncomp, cl_out *o)
{
    size_t t, c, n = 0;
    o->cell_first = (uint32_t *)svam__calloc(ctx, ncomp + 1, sizeof(uint32_t));
    o->cell_tris = (uint32_t *)svam__malloc_array(ctx, 2 * o->nt + 1, sizeof(uint32_t));
    o->cell_flip = (unsigned char *)svam__malloc(ctx, 2 * o->nt + 1);
    o->cell_volume = (double *)svam__calloc(ctx, ncomp ? ncomp : 1, sizeof(double));
    if (!o->cell_first || !o->cell_tris || !o->cell_flip || !o->cell_volume)
        return svam__nomem(ctx, "clean cell lists");
    for (c = 0; c < ncomp; c++) {
        svam__xsum xs;
        svam__xsum_init(&xs);
        o->cell_first[c] = (uint32_t)n;
        for (t = 0; t < o->nt; t++) {
            int k;
            for (k = 0; k < 2; k++)
                if (o->label[2 * t + k] == (int32_t)c) {
                    const double *p = o->V + 3 * (size_t)o->T[3 * t],
                                 *q = o->V + 3 * (size_t)o->T[3 * t + 1],
                                 *r = o->V + 3 * (size_t)o->T[3 * t + 2];
                    o->cell_tris[n] = (uint32_t)t;
                    o->cell_flip[n++] = (unsigned char)k;
                    if (k)
                        svam__xsum_add_det(&xs, p, r, q);
                    else
                        svam__xsum_add_det(&xs, p, q, r);
                }
        }
        o->cell_volume[c] = svam__xsum_round(&xs) / 6.0;
    }
    o->cell_first[ncomp] = (uint32_t)n;
    return SVAM_OK;
}

svam_status svam__clean_compact(cl_state *s, size_t ncomp, cl_out *o)
{
    uint32_t *map = (uint32_t *)svam__malloc_array(s->ctx, s->nv ? s->nv : 1, sizeof(uint32_t));
    size_t t, v, nt = 0, nv = 0;
    int k;
    svam_status st;
    memset(o, 0, sizeof *o);
    if (!map)
        return svam__nomem(s->ctx, "clean compaction");
    for (v = 0; v < s->nv; v++)
        map[v] = SVAM_NONE;
    for (t = 0; t < s->nt; t++)
        if (s->alive[t]) {
            nt++;
            for (k = 0; k < 3; k++)
                map[s->T[3 * t + k]] = 0;
        }
    for (v = 0; v < s->nv; v++)
        if (map[v] == 0)
            map[v] = (uint32_t)nv++;
    o->V = (double *)svam__malloc_array(s->ctx, nv ? nv : 1, 3 * sizeof(double));
    o->T = (uint32_t *)svam__malloc_array(s->ctx, nt ? nt : 1, 3 * sizeof(uint32_t));
    o->label = (int32_t *)svam__malloc_array(s->ctx, nt ? nt : 1, 2 * sizeof(int32_t));
    if (!o->V || !o->T || !o->label) {
        svam__free(s->ctx, map);
        return svam__nomem(s->ctx, "clean compaction");
    }
    for (v = 0; v < s->nv; v++)
        if (map[v] != SVAM_NONE)
            memcpy(o->V + 3 * (size_t)map[v], s->V + 3 * v, 3 * sizeof(double));
    o->nv = nv;
    for (t = 0, nt = 0; t < s->nt; t++)
        if (s->alive[t]) {
            for (k = 0; k < 3; k++)
                o->T[3 * nt + k] = map[s->T[3 * t + k]];
            o->label[2 * nt] = s->L[2 * t], o->label[2 * nt + 1] = s->L[2 * t + 1];
            nt++;
        }
    o->nt = nt;
    svam__free(s->ctx, map);
    st = build_cells(s->ctx, ncomp, o);
    return st;
}
