/* tet/tet_where.c — where a PLC that TetGen could not mesh is in trouble, for the
 * message of a run whose every switch set failed: the facet nearest to a point TetGen's
 * output gave (a face it left in no tet), or, when it gave none (a crash or a failed
 * assertion says nothing of the place), the PLC's tightest place: the vertex closest to
 * a facet it is not on, relative to the vertex's shortest edge. Near-coincident facets,
 * slivers and walls that almost touch a component are what trips TetGen 1.5.0
 * (docs/tetgen.md), and each of them is such a place.
 * Everything here is in doubles: it names a place, it decides nothing. */
#include "internal.h"
#include "core/internal.h"
#include "geom/internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static double dist3(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static void facet_name(const svam_plc *plc, const svam_tet_options *o, size_t f, char *buf,
                       size_t size)
{
    if (o->describe_facet)
        o->describe_facet(o->describe_user, f, buf, size);
    else
        snprintf(buf, size, "PLC facet %lu (marker %ld)", (unsigned long)f,
                 (long)(plc->marker ? plc->marker[f] : 0));
}

/* Distance from p to facet f and its closest point c. */
static double facet_dist(const svam_plc *plc, size_t f, const double *p, double *c)
{
    const uint32_t *t = plc->T + 3 * f;
    svam__closest_on_triangle(p, plc->V + 3 * (size_t)t[0], plc->V + 3 * (size_t)t[1],
                              plc->V + 3 * (size_t)t[2], c);
    return dist3(p, c);
}

typedef struct tight {
    const svam_plc *plc;
    const double *e;   /* #nv shortest facet edge at each vertex */
    size_t v;          /* the vertex queried */
    double best;       /* smallest distance / e[v] so far */
    size_t bv, bf;     /* its vertex and facet */
    double bd, bp[3];  /* its distance and the point halfway */
} tight;

static svam_status tight_hit(void *user, uint32_t f)
{
    tight *k = (tight *)user;
    const uint32_t *t = k->plc->T + 3 * (size_t)f;
    const double *p = k->plc->V + 3 * k->v;
    double c[3], d;
    int a;
    if (t[0] == k->v || t[1] == k->v || t[2] == k->v)
        return SVAM_OK;
    d = facet_dist(k->plc, f, p, c);
    if (d / k->e[k->v] < k->best) {
        k->best = d / k->e[k->v];
        k->bv = k->v, k->bf = f, k->bd = d;
        for (a = 0; a < 3; a++)
            k->bp[a] = 0.5 * (p[a] + c[a]);
    }
    return SVAM_OK;
}

/* The tightest place (see the top): on a closed surface every vertex has a facet it is
 * not on within its shortest edge (the far end's other facets), so a query box of that
 * half-width finds it and the ratio is at most 1. SVAM_E_NOMEM, or SVAM_OK with
 * k->best = HUGE_VAL when the PLC has no such place. */
static svam_status tightest(svam_ctx *ctx, const svam_plc *plc, tight *k)
{
    double *e = (double *)svam__malloc_array(ctx, plc->nv ? plc->nv : 1, sizeof *e);
    double *boxes = (double *)svam__malloc_array(ctx, plc->nt ? plc->nt : 1, 6 * sizeof *boxes);
    svam__bvh bvh;
    svam_status st = SVAM_OK;
    size_t i, f;
    int a, j;
    memset(&bvh, 0, sizeof bvh);
    k->plc = plc, k->e = e, k->best = HUGE_VAL;
    if (!e || !boxes) {
        svam__free(ctx, e);
        svam__free(ctx, boxes);
        return svam__nomem(ctx, "TetGen failure place");
    }
    for (i = 0; i < plc->nv; i++)
        e[i] = HUGE_VAL;
    for (f = 0; f < plc->nt; f++) {
        const uint32_t *t = plc->T + 3 * f;
        for (j = 0; j < 3; j++) {
            double l = dist3(plc->V + 3 * (size_t)t[j], plc->V + 3 * (size_t)t[(j + 1) % 3]);
            if (l < e[t[j]]) e[t[j]] = l;
            if (l < e[t[(j + 1) % 3]]) e[t[(j + 1) % 3]] = l;
        }
        for (a = 0; a < 3; a++) {
            boxes[6 * f + a] = boxes[6 * f + a + 3] = plc->V[3 * (size_t)t[0] + a];
            for (j = 1; j < 3; j++) {
                double x = plc->V[3 * (size_t)t[j] + a];
                if (x < boxes[6 * f + a]) boxes[6 * f + a] = x;
                if (x > boxes[6 * f + a + 3]) boxes[6 * f + a + 3] = x;
            }
        }
    }
    st = svam__bvh_build(ctx, boxes, plc->nt, &bvh);
    for (i = 0; !st && i < plc->nv; i++) {
        double q[6], r;
        if (!(e[i] > 0) || e[i] == HUGE_VAL) /* a free vertex, on no facet */
            continue;
        r = e[i] * (k->best < 1 ? k->best : 1);
        for (a = 0; a < 3; a++)
            q[a] = plc->V[3 * i + a] - r, q[a + 3] = plc->V[3 * i + a] + r;
        k->v = i;
        st = svam__bvh_query(ctx, &bvh, q, tight_hit, k);
    }
    svam__bvh_free(ctx, &bvh);
    svam__free(ctx, boxes);
    svam__free(ctx, e);
    return st;
}

void svam__tet_where(svam_ctx *ctx, const svam_plc *plc, const svam_tet_options *o,
                     const double *point, char *buf, size_t size)
{
    char a[SVAM__TET_NAME_SIZE], b[SVAM__TET_NAME_SIZE];
    buf[0] = '\0';
    if (plc->nt == 0)
        return;
    if (point) { /* the facet nearest to TetGen's place */
        size_t f, best = 0;
        double c[3], d, bd = HUGE_VAL;
        for (f = 0; f < plc->nt; f++)
            if ((d = facet_dist(plc, f, point, c)) < bd)
                bd = d, best = f;
        facet_name(plc, o, best, a, sizeof a);
        snprintf(buf, size, "near (%.6g, %.6g, %.6g), on %s (a face TetGen left in no tet)",
                 point[0], point[1], point[2], a);
    } else {
        tight k;
        size_t f;
        char msg[sizeof ctx->message];
        memcpy(msg, ctx->message, sizeof msg); /* the failure's message stays */
        memset(&k, 0, sizeof k);
        if (tightest(ctx, plc, &k) != SVAM_OK || k.best == HUGE_VAL) {
            memcpy(ctx->message, msg, sizeof msg);
            return;
        }
        memcpy(ctx->message, msg, sizeof msg);
        for (f = 0; f < plc->nt; f++) /* a facet of the vertex, for its name */
            if (plc->T[3 * f] == k.bv || plc->T[3 * f + 1] == k.bv || plc->T[3 * f + 2] == k.bv)
                break;
        facet_name(plc, o, f, a, sizeof a);
        facet_name(plc, o, k.bf, b, sizeof b);
        if (!strcmp(a, b)) /* a sliver or a fold of one surface */
            snprintf(b, sizeof b, "itself");
        snprintf(buf, size, "near (%.9g, %.9g, %.9g), where %s comes within %.3g of %s (TetGen "
                 "gave no place: this is the PLC's tightest, %.2g of the shortest edge there)",
                 k.bp[0], k.bp[1], k.bp[2], a, k.bd, b, k.best);
    }
}
