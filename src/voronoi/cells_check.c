/* voronoi/cells_check.c — the exact checks of the cells against the components: no two
 * components share a point, and no cell facet meets a component surface (exact
 * triangle-triangle tests over a BVH of the components' triangles, which sample.c's
 * mirrored feet and clean.c's safety tests query too).
 * Based on: exact triangle-triangle intersection of svam/predicates.h (tritri.c). */
#include "voronoi/internal.h"
#include <stdio.h>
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

/* A point where triangles a and b meet (for messages; they do meet, by the exact test):
 * of the vertices of each and the crossings of each one's edges with the other's plane,
 * the one closest to the other triangle, halfway to its closest point there. Precision:
 * rounding for crossings and vertices lying on the other triangle, which covers every
 * non-coplanar contact; two coplanar triangles overlapping with no vertex inside the
 * other give a point of both within their distance of the overlap. */
static void contact_point(const double *const a[3], const double *const b[3], double out[3])
{
    double best = HUGE_VAL;
    int side, i, k;
    for (side = 0; side < 2; side++) {
        const double *const *s = side ? b : a, *const *o = side ? a : b;
        double e1[3], e2[3], n[3], sd[3];
        for (k = 0; k < 3; k++)
            e1[k] = o[1][k] - o[0][k], e2[k] = o[2][k] - o[0][k];
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        for (i = 0; i < 3; i++)
            sd[i] = n[0] * (s[i][0] - o[0][0]) + n[1] * (s[i][1] - o[0][1]) +
                    n[2] * (s[i][2] - o[0][2]);
        for (i = 0; i < 6; i++) { /* 0..2 the vertices, 3..5 the crossing of edge i-3 */
            double x[3], c[3], d2 = 0;
            int j = i % 3, j2 = (j + 1) % 3;
            if (i < 3)
                memcpy(x, s[j], sizeof x);
            else if ((sd[j] < 0 && sd[j2] > 0) || (sd[j] > 0 && sd[j2] < 0))
                for (k = 0; k < 3; k++)
                    x[k] = s[j][k] + sd[j] / (sd[j] - sd[j2]) * (s[j2][k] - s[j][k]);
            else
                continue;
            svam__closest_on_triangle(x, o[0], o[1], o[2], c);
            for (k = 0; k < 3; k++)
                d2 += (x[k] - c[k]) * (x[k] - c[k]);
            if (d2 < best) {
                best = d2;
                for (k = 0; k < 3; k++)
                    out[k] = 0.5 * (x[k] + c[k]);
            }
        }
    }
}

/* Names longer than this keep their last NAME_TAIL characters (the file name) behind
 * "...": the message of svam__cells_touch_fail stays within SVAM_MESSAGE_SIZE. */
#define NAME_TAIL 40

/* "N" or "N (name)" into buf, with *hint the name (its tail) or fallback. */
static void comp_label(const char *const *names, size_t i, const char *fallback, char *buf,
                       size_t size, char *hint, size_t hsize)
{
    const char *nm = names && names[i] && names[i][0] ? names[i] : NULL;
    size_t len = nm ? strlen(nm) : 0;
    const char *dots = len > NAME_TAIL ? "..." : "";
    const char *tail = nm + (len > NAME_TAIL ? len - NAME_TAIL : 0);
    if (nm) {
        snprintf(buf, size, "%zu (%s%s)", i + 1, dots, tail);
        snprintf(hint, hsize, "%s%s", dots, tail);
    } else {
        snprintf(buf, size, "%zu", i + 1);
        snprintf(hint, hsize, "%s", fallback);
    }
}

svam_status svam__cells_touch_fail(svam_ctx *ctx, const char *const *names, size_t a,
                                   size_t b, const double p[3], const char *detail)
{
    char la[NAME_TAIL + 32], lb[NAME_TAIL + 32], ha[NAME_TAIL + 4], hb[NAME_TAIL + 4];
    comp_label(names, a < b ? a : b, "A.stl", la, sizeof la, ha, sizeof ha);
    comp_label(names, a < b ? b : a, "B.stl", lb, sizeof lb, hb, sizeof hb);
    return svam__fail(ctx, SVAM_E_GEOMETRY,
                      "components %s and %s overlap or touch near (%.6g, %.6g, %.6g)%s; "
                      "merge them into one component file (svam boolean %s union %s -o "
                      "MERGED.stl) or move them apart (any gap > 0; twice the min wall "
                      "leaves each a printable layer)",
                      la, lb, p[0], p[1], p[2], detail, ha, hb);
}

svam_status svam__cells_check_overlap(svam_ctx *ctx, const svam_mesh *comp,
                                      const svam__comp_tris *sc, const char *const *names)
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
        const double *pa[3], *pb[3];
        double p[3];
        char detail[64];
        tri_of(&k, k.hit, pa);
        tri_of(&k, k.hit2, pb);
        contact_point(pa, pb, p);
        snprintf(detail, sizeof detail, " (triangle %u of %u meets triangle %u of %u)",
                 sc->tri_local[k.hit], a + 1, sc->tri_local[k.hit2], b + 1);
        return svam__cells_touch_fail(ctx, names, a, b, p, detail);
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