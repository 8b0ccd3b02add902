/* geom/round_sheets.c — separating sheets of the rounded solids that touch each other
 * (round.c rounds; this gives touching sheets positions of their own first). */
#include "geom/round_internal.h"

#include "svam/predicates.h"

#include <math.h>
#include <string.h>

/* ---- sheets that touch at a point ------------------------------------------------------
 * A Boolean result can hold two sheets that meet at a single point: coincident vertices of
 * separate fans, where snapping put the tip of one surface onto another (a layer grazing
 * an outline face). The exact result is a valid solid in index terms, but one position
 * with two fans is no valid STL (a slicer welds by position). Each such sheet but the
 * flattest gets a vertex of its own, 4 float steps along its normal, into whichever
 * side does not make it cross the other sheets there (tested exactly); the full check of
 * the first pass then tests everything as usual. */

typedef struct sheet_corner {
    uint32_t k, t;   /* mesh, triangle */
    uint32_t c;      /* corner of t at the vertex */
    uint32_t sheet;  /* index into the vertex's neighbour table, then its root */
} sheet_corner;

typedef struct sheet_scratch {
    svam__vec corners;   /* sheet_corner */
    svam__vec nbr;       /* uint32_t global ids of the neighbours */
    svam__vec parent;    /* uint32_t union-find over nbr */
} sheet_scratch;

static uint32_t nbr_root(uint32_t *par, uint32_t x)
{
    while (par[x] != x)
        x = par[x] = par[par[x]];
    return x;
}

/* Index of global vertex v in the neighbour table, added when new. */
static svam_status nbr_index(rstate *S, sheet_scratch *w, uint32_t v, uint32_t *idx)
{
    size_t i;
    svam_status st;
    for (i = 0; i < w->nbr.len; i++)
        if (SVAM__VEC_AT(&w->nbr, uint32_t, i) == v) {
            *idx = (uint32_t)i;
            return SVAM_OK;
        }
    *idx = (uint32_t)w->nbr.len;
    st = svam__vec_push(S->ctx, &w->nbr, &v, 1);
    if (st == SVAM_OK)
        st = svam__vec_push(S->ctx, &w->parent, idx, 1);
    return st;
}

/* The corners of every mesh at vertex g, each labelled with its sheet (the union of the
 * edges at g that triangles share, across all meshes). *nsheets = how many sheets. */
static svam_status gather_sheets(rstate *S, sheet_scratch *w, uint32_t g, size_t *nsheets)
{
    size_t k, i;
    svam_status st = SVAM_OK;
    w->corners.len = w->nbr.len = w->parent.len = 0;
    for (k = 0; k < S->n && st == SVAM_OK; k++) {
        const rmesh *m = &S->m[k];
        for (i = m->off[g]; i < m->off[g + 1] && st == SVAM_OK; i++) {
            sheet_corner sc;
            uint32_t a, b, ia = 0, ib = 0, *par;
            sc.k = (uint32_t)k, sc.t = m->inc[i];
            sc.c = m->T[3 * sc.t] == g ? 0 : m->T[3 * sc.t + 1] == g ? 1 : 2;
            a = m->T[3 * sc.t + (sc.c + 1) % 3];
            b = m->T[3 * sc.t + (sc.c + 2) % 3];
            st = nbr_index(S, w, a, &ia);
            if (st == SVAM_OK)
                st = nbr_index(S, w, b, &ib);
            if (st != SVAM_OK)
                break;
            par = (uint32_t *)w->parent.data;
            par[nbr_root(par, ia)] = nbr_root(par, ib);
            sc.sheet = ia;
            st = svam__vec_push(S->ctx, &w->corners, &sc, 1);
        }
    }
    *nsheets = 0;
    if (st == SVAM_OK) {
        uint32_t *par = (uint32_t *)w->parent.data;
        for (i = 0; i < w->corners.len; i++) {
            sheet_corner *sc = &SVAM__VEC_AT(&w->corners, sheet_corner, i);
            sc->sheet = nbr_root(par, sc->sheet);
        }
        for (i = 0; i < w->nbr.len; i++)
            *nsheets += par[i] == i;
    }
    return st;
}

/* Sum of the (g, a, b) normals of a sheet's corners in its first mesh (in later meshes the
 * shared faces appear reversed and would cancel), and its flatness |Σn| / Σ|n|. */
static void sheet_normal(const rstate *S, const sheet_scratch *w, uint32_t sheet, double n[3],
                         double *flatness)
{
    const sheet_corner *cs = (const sheet_corner *)w->corners.data;
    uint32_t first = UINT32_MAX;
    double sum_len = 0;
    size_t i;
    n[0] = n[1] = n[2] = 0;
    for (i = 0; i < w->corners.len; i++)
        if (cs[i].sheet == sheet && cs[i].k < first)
            first = cs[i].k;
    for (i = 0; i < w->corners.len; i++) {
        const uint32_t *f = S->m[cs[i].k].T + 3 * (size_t)cs[i].t;
        double q[3];
        if (cs[i].sheet != sheet || cs[i].k != first)
            continue;
        svam__round_tri_normal(S->P + 3 * (size_t)f[0], S->P + 3 * (size_t)f[1], S->P + 3 * (size_t)f[2], q);
        n[0] += q[0], n[1] += q[1], n[2] += q[2];
        sum_len += sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    }
    *flatness = sum_len > 0 ? sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) / sum_len : 0;
}

/* 1 if the sheet's triangles, with g at position p (id pid), cross a triangle of another
 * sheet at g in the same mesh (exact). */
static int sheet_crosses(const rstate *S, const sheet_scratch *w, uint32_t sheet, uint32_t g,
                         const double *p, uint32_t pid)
{
    const sheet_corner *cs = (const sheet_corner *)w->corners.data;
    size_t i, j;
    int c;
    for (i = 0; i < w->corners.len; i++) {
        const uint32_t *f;
        const double *A[3];
        uint64_t ia[3];
        if (cs[i].sheet != sheet)
            continue;
        f = S->m[cs[i].k].T + 3 * (size_t)cs[i].t;
        for (c = 0; c < 3; c++) {
            A[c] = f[c] == g ? p : S->P + 3 * (size_t)f[c];
            ia[c] = f[c] == g ? pid : f[c];
        }
        for (j = 0; j < w->corners.len; j++) {
            const uint32_t *h;
            const double *B[3];
            uint64_t ib[3];
            if (cs[j].sheet == sheet || cs[j].k != cs[i].k)
                continue;
            h = S->m[cs[j].k].T + 3 * (size_t)cs[j].t;
            for (c = 0; c < 3; c++)
                B[c] = S->P + 3 * (size_t)h[c], ib[c] = h[c];
            if (svam_tri_tri_improper(A, ia, B, ib))
                return 1;
        }
    }
    return 0;
}

/* Give sheet `sheet` at g a vertex of its own, moved 4 float ulps along ±its normal:
 * the first side that crosses nothing. *done = 1 when it moved. */
static svam_status move_sheet(rstate *S, sheet_scratch *w, uint32_t g, uint32_t sheet, int *done)
{
    const double *pg;
    double n[3], flat, len, mag, step, p[3];
    int side, c;
    size_t i;
    svam_status st;
    *done = 0;
    sheet_normal(S, w, sheet, n, &flat);
    len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(len > 0))
        return SVAM_OK;
    st = svam__round_grow(S);
    if (st != SVAM_OK)
        return st;
    pg = S->P + 3 * (size_t)g; /* after the growth, which may move S->P */
    mag = fmax(fabs(pg[0]), fmax(fabs(pg[1]), fabs(pg[2])));
    if (S->to_float) /* 4 ulps at g of the coordinates kept */
        step = 4.0 * ldexp(1.0, (mag > 0 ? ilogb(mag) : -126) - 23);
    else
        step = 4.0 * ldexp(1.0, (mag > 0 ? ilogb(mag) : -1022) - 52);
    for (side = -1; side <= 1 && !*done; side += 2) { /* into the first mesh's solid first */
        for (c = 0; c < 3; c++)
            p[c] = S->to_float ? (double)(float)(pg[c] + side * step * n[c] / len)
                               : pg[c] + side * step * n[c] / len;
        if ((p[0] == pg[0] && p[1] == pg[1] && p[2] == pg[2]) ||
            sheet_crosses(S, w, sheet, g, p, (uint32_t)S->ng))
            continue;
        memcpy(S->P + 3 * S->ng, p, sizeof p);
        S->alias[S->ng] = (uint32_t)S->ng;
        S->mark[S->ng] = 0;
        for (i = 0; i < w->corners.len; i++) {
            const sheet_corner *sc = &SVAM__VEC_AT(&w->corners, sheet_corner, i);
            if (sc->sheet == sheet)
                S->m[sc->k].T[3 * (size_t)sc->t + sc->c] = (uint32_t)S->ng;
        }
        S->ng++;
        *done = 1;
    }
    return SVAM_OK;
}

/* Separate the sheets at every vertex where several meet; *separated counts the moved
 * sheets. Vertices stay float-exact. */
svam_status svam__round_separate_point_sheets(rstate *S, size_t *separated)
{
    sheet_scratch w;
    size_t k, ng0 = S->ng;
    uint32_t g;
    svam_status st = SVAM_OK;
    memset(&w, 0, sizeof w);
    svam__vec_init(&w.corners, sizeof(sheet_corner));
    svam__vec_init(&w.nbr, sizeof(uint32_t));
    svam__vec_init(&w.parent, sizeof(uint32_t));
    for (k = 0; k < S->n && st == SVAM_OK; k++)
        st = svam__round_incidence(S, &S->m[k]);
    for (g = 0; g < ng0 && st == SVAM_OK; g++) {
        size_t nsheets = 0, i;
        uint32_t keep = UINT32_MAX;
        double best = -1;
        st = gather_sheets(S, &w, g, &nsheets);
        if (st != SVAM_OK || nsheets < 2)
            continue;
        for (i = 0; i < w.nbr.len; i++) /* the flattest sheet stays */
            if (SVAM__VEC_AT(&w.parent, uint32_t, i) == i) {
                double n[3], flat;
                sheet_normal(S, &w, (uint32_t)i, n, &flat);
                if (flat > best)
                    best = flat, keep = (uint32_t)i;
            }
        for (i = 0; i < w.nbr.len && st == SVAM_OK; i++)
            if (SVAM__VEC_AT(&w.parent, uint32_t, i) == i && i != keep) {
                int done = 0;
                st = move_sheet(S, &w, g, (uint32_t)i, &done);
                *separated += (size_t)done;
            }
    }
    svam__vec_free(S->ctx, &w.corners);
    svam__vec_free(S->ctx, &w.nbr);
    svam__vec_free(S->ctx, &w.parent);
    return st;
}

