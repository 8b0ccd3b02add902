/* voronoi/cells_check.c — the exact checks of the cells against the components: no two
 * components share a point, and no cell facet meets a component surface (exact
 * triangle-triangle tests over a BVH of the components' triangles, which sample.c's
 * mirrored feet and clean.c's safety tests query too).
 * Based on: exact triangle-triangle intersection of svam/predicates.h (tritri.c). */
#include "voronoi/internal.h"
#include <string.h>

typedef struct chk {
    const svam_mesh *comp;
    const uint32_t *tri_comp;  /* #all component triangles -> component */
    const uint32_t *tri_local; /* -> triangle index in its component */
    const double *q[3];
    uint32_t hit, hit2;
} chk;

static void tri_of(const chk *k, uint32_t g, const double *p[3])
{
    const svam_mesh *m = &k->comp[k->tri_comp[g]];
    const uint32_t *t = m->T + 3 * (size_t)k->tri_local[g];
    int j;
    for (j = 0; j < 3; j++)
        p[j] = m->V + 3 * (size_t)t[j];
}

static svam_status hit_cell(void *user, uint32_t g)
{
    chk *k = user;
    const double *p[3];
    tri_of(k, g, p);
    if (svam_tri_tri_intersect(k->q, p)) {
        k->hit = g;
        return SVAM_E_GEOMETRY;
    }
    return SVAM_OK;
}

static svam_status hit_pair(void *user, uint32_t g, uint32_t h)
{
    chk *k = user;
    const double *p[3], *q[3];
    if (k->tri_comp[g] == k->tri_comp[h])
        return SVAM_OK;
    tri_of(k, g, p);
    tri_of(k, h, q);
    if (svam_tri_tri_intersect(p, q)) {
        k->hit = g;
        k->hit2 = h;
        return SVAM_E_GEOMETRY;
    }
    return SVAM_OK;
}

void svam__comp_tris_free(svam_ctx *ctx, svam__comp_tris *ct)
{
    svam__bvh_free(ctx, &ct->bvh);
    svam__free(ctx, ct->tri_comp);
    svam__free(ctx, ct->tri_local);
    memset(ct, 0, sizeof *ct);
}

svam_status svam__comp_tris_build(svam_ctx *ctx, const svam_mesh *comp, size_t ncomp,
                                  svam__comp_tris *ct)
{
    size_t c, t, g = 0, n;
    double *boxes;
    svam_status st;
    memset(ct, 0, sizeof *ct);
    for (c = 0; c < ncomp; c++)
        ct->ntri += comp[c].nt;
    if (ct->ntri > UINT32_MAX)
        return svam__fail(ctx, SVAM_E_LIMIT, "%zu component triangles (at most %lu)", ct->ntri,
                          (unsigned long)UINT32_MAX);
    n = ct->ntri ? ct->ntri : 1;
    boxes = svam__malloc_array(ctx, n, 6 * sizeof *boxes);
    ct->tri_comp = svam__malloc_array(ctx, n, sizeof *ct->tri_comp);
    ct->tri_local = svam__malloc_array(ctx, n, sizeof *ct->tri_local);
    if (!boxes || !ct->tri_comp || !ct->tri_local) {
        svam__free(ctx, boxes);
        svam__comp_tris_free(ctx, ct);
        return svam__nomem(ctx, "component triangles");
    }
    for (c = 0; c < ncomp; c++)
        for (t = 0; t < comp[c].nt; t++, g++) {
            svam__tri_box(&comp[c], t, boxes + 6 * g);
            ct->tri_comp[g] = (uint32_t)c;
            ct->tri_local[g] = (uint32_t)t;
        }
    st = svam__bvh_build(ctx, boxes, ct->ntri, &ct->bvh);
    svam__free(ctx, boxes);
    if (st)
        svam__comp_tris_free(ctx, ct);
    return st;
}

svam_status svam__cells_check_overlap(svam_ctx *ctx, const svam_mesh *comp,
                                      const svam__comp_tris *sc)
{
    chk k;
    svam_status st;
    memset(&k, 0, sizeof k);
    k.comp = comp;
    k.tri_comp = sc->tri_comp;
    k.tri_local = sc->tri_local;
    st = svam__bvh_self_pairs(ctx, &sc->bvh, hit_pair, &k);
    if (st == SVAM_E_GEOMETRY) {
        uint32_t a = sc->tri_comp[k.hit], b = sc->tri_comp[k.hit2];
        return svam__fail(ctx, SVAM_E_GEOMETRY,
                          "components %u and %u overlap or touch (triangle %u of component "
                          "%u meets triangle %u of component %u)",
                          (a < b ? a : b) + 1, (a < b ? b : a) + 1, sc->tri_local[k.hit],
                          a + 1, sc->tri_local[k.hit2], b + 1);
    }
    return st;
}

svam_status svam__cells_check_facets(svam_ctx *ctx, const svam_mesh *comp,
                                     const svam__comp_tris *sc, const svam_cells *cells,
                                     int *ca, int *cb)
{
    chk k;
    size_t i;
    svam_status st = SVAM_OK;
    memset(&k, 0, sizeof k);
    k.comp = comp;
    k.tri_comp = sc->tri_comp;
    k.tri_local = sc->tri_local;
    for (i = 0; i < cells->nt && !st; i++) {
        double q[6];
        int j, a;
        for (j = 0; j < 3; j++)
            k.q[j] = cells->V + 3 * (size_t)cells->T[3 * i + (size_t)j];
        for (a = 0; a < 3; a++) {
            q[a] = q[a + 3] = k.q[0][a];
            for (j = 1; j < 3; j++) {
                if (k.q[j][a] < q[a]) q[a] = k.q[j][a];
                if (k.q[j][a] > q[a + 3]) q[a + 3] = k.q[j][a];
            }
        }
        st = svam__bvh_query(ctx, &sc->bvh, q, hit_cell, &k);
        if (st == SVAM_E_GEOMETRY) {
            int l0 = cells->label[2 * i], l1 = cells->label[2 * i + 1];
            int hc = (int)sc->tri_comp[k.hit];
            *ca = hc;
            *cb = hc == l0 ? l1 : l0;
        }
    }
    return st;
}