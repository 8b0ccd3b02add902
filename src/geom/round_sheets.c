/* geom/round_sheets.c — separating sheets of the rounded solids that touch each other
 * (round.c rounds; this gives touching sheets positions of their own first). */
#include "geom/round_internal.h"

#include "svam/predicates.h"

#include <math.h>
#include <string.h>

static void round_to_float(double p[3]);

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
            p[c] = pg[c] + side * step * n[c] / len;
        if (S->to_float)
            round_to_float(p);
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

/* ---- sheets that touch along edges ----------------------------------------------------
 * Where a solid touches itself along an edge (or a chain of edges), the exact Boolean
 * keeps a separate copy of each vertex there for each sheet, so it stays 2-manifold in
 * index terms (svam/csg.h). The weld by coordinates would merge the copies into a
 * non-manifold edge, so copies of one mesh at one position stay separate vertices
 * wherever that mesh has an edge used more than twice; each copy but one is then moved a
 * few float (or double) steps into its own solid, along its sheet's normal. Inward, the
 * sheet only retreats: it cannot reach another solid it shares a face with (it leaves a
 * gap of those few steps there instead, of no volume to speak of), and whether it
 * crosses its own mesh's other sheet there is tested exactly. The copy kept in place is
 * the one whose triangles the other meshes share most, so the gaps are fewest. */

typedef struct edge_split {
    uint32_t id;      /* the copy's new global vertex */
    uint32_t origin;  /* the vertex it was split from (same position until it moves) */
    uint32_t k;       /* its mesh */
    uint32_t moved;   /* 1 once it has a position of its own */
} edge_split;

void svam__round_splits_init(svam__vec *splits)
{
    svam__vec_init(splits, sizeof(edge_split));
}

/* Number of triangles of m at g that have vertex x too (the uses of edge g-x). */
static uint32_t edge_uses(const rmesh *m, uint32_t g, uint32_t x)
{
    uint32_t i, n = 0;
    for (i = m->off[g]; i < m->off[g + 1]; i++)
        n += (uint32_t)svam__round_tri_has(m->T + 3 * (size_t)m->inc[i], x);
    return n;
}

static int degenerate_ids(const uint32_t *f)
{
    return f[0] == f[1] || f[1] == f[2] || f[2] == f[0];
}

/* 1 if a mesh other than k has a triangle with the vertices of f, which has g (looked up
 * at g: the other corners may be copies split off already, which only mesh k has). */
static int shared_elsewhere(const rstate *S, size_t k, uint32_t g, const uint32_t *f)
{
    size_t j;
    uint32_t i;
    for (j = 0; j < S->n; j++) {
        const rmesh *o = &S->m[j];
        if (j == k)
            continue;
        for (i = o->off[g]; i < o->off[g + 1]; i++) {
            const uint32_t *h = o->T + 3 * (size_t)o->inc[i];
            if (svam__round_tri_has(h, f[0]) && svam__round_tri_has(h, f[1]) &&
                svam__round_tri_has(h, f[2]))
                return 1;
        }
    }
    return 0;
}

/* Split the copies of mesh k at g (corners told apart by their vertex in the input mesh
 * `orig`): all but the most shared get new global ids, recorded in splits. */
static svam_status split_copies(rstate *S, size_t k, const svam_mesh *orig, uint32_t g,
                                svam__vec *splits)
{
    enum { MAX_COPIES = 16 };
    rmesh *m = &S->m[k];
    uint32_t copy[MAX_COPIES], score[MAX_COPIES], newid[MAX_COPIES], i, c, ncopies = 0, keep = 0;
    svam_status st = SVAM_OK;
    for (i = m->off[g]; i < m->off[g + 1]; i++) {
        size_t t = m->inc[i];
        const uint32_t *f = m->T + 3 * t;
        uint32_t o;
        int corner = f[0] == g ? 0 : f[1] == g ? 1 : 2;
        if (degenerate_ids(f) || !svam__round_tri_has(f, g))
            continue;
        o = orig->T[3 * t + (size_t)corner];
        for (c = 0; c < ncopies && copy[c] != o; c++)
            ;
        if (c == ncopies) {
            if (ncopies == MAX_COPIES)
                return SVAM_OK; /* not a contact the Boolean leaves: left to the check */
            copy[ncopies] = o, score[ncopies++] = 0;
        }
        score[c] += (uint32_t)shared_elsewhere(S, k, g, f);
    }
    if (ncopies < 2)
        return SVAM_OK;
    for (c = 1; c < ncopies; c++) /* vertices the float rounding merged are no contact */
        if (memcmp(orig->V + 3 * (size_t)copy[c], orig->V + 3 * (size_t)copy[0],
                   3 * sizeof(double)) != 0)
            return SVAM_OK;
    for (c = 1; c < ncopies; c++)
        if (score[c] > score[keep])
            keep = c;
    for (c = 0; c < ncopies && st == SVAM_OK; c++) {
        edge_split sp;
        newid[c] = g;
        if (c == keep)
            continue;
        st = svam__round_grow(S);
        if (st != SVAM_OK)
            break;
        newid[c] = (uint32_t)S->ng;
        memcpy(S->P + 3 * S->ng, S->P + 3 * (size_t)g, 3 * sizeof(double));
        S->alias[S->ng] = (uint32_t)S->ng;
        S->mark[S->ng] = 0;
        S->ng++;
        sp.id = newid[c], sp.origin = g, sp.k = (uint32_t)k, sp.moved = 0;
        st = svam__vec_push(S->ctx, splits, &sp, 1);
    }
    for (i = m->off[g]; st == SVAM_OK && i < m->off[g + 1]; i++) {
        size_t t = m->inc[i];
        uint32_t *f = m->T + 3 * t;
        int corner;
        if (degenerate_ids(f) || !svam__round_tri_has(f, g))
            continue;
        corner = f[0] == g ? 0 : f[1] == g ? 1 : 2;
        for (c = 0; c < ncopies && copy[c] != orig->T[3 * t + (size_t)corner]; c++)
            ;
        f[corner] = newid[c];
    }
    return st;
}

svam_status svam__round_split_edge_contacts(rstate *S, const svam_mesh *meshes,
                                            svam__vec *splits)
{
    size_t k, ng0 = S->ng;
    uint32_t g, i;
    svam_status st = SVAM_OK;
    uint8_t *contact = (uint8_t *)svam__malloc_array(S->ctx, ng0 ? ng0 : 1, 1);
    if (!contact)
        return svam__nomem(S->ctx, "float rounding");
    for (k = 0; k < S->n && st == SVAM_OK; k++)
        st = svam__round_incidence(S, &S->m[k]);
    for (k = 0; k < S->n && st == SVAM_OK; k++) {
        rmesh *m = &S->m[k];
        size_t nmarked = 0;
        memset(contact, 0, ng0 ? ng0 : 1);
        /* first every end of an edge used more than twice, then the splits: splitting at
         * one end must not hide the contact from the other */
        for (g = 0; g < ng0; g++)
            for (i = m->off[g]; i < m->off[g + 1]; i++) {
                const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
                int c;
                if (degenerate_ids(f))
                    continue;
                for (c = 0; c < 3; c++)
                    if (f[c] > g && edge_uses(m, g, f[c]) > 2) {
                        contact[g] = contact[f[c]] = 1;
                        nmarked++;
                    }
            }
        for (g = 0; nmarked && g < ng0 && st == SVAM_OK; g++)
            if (contact[g])
                st = split_copies(S, k, &meshes[k], g, splits);
        /* the splits changed corners the incidence lists: rebuild for the next mesh */
        if (nmarked && st == SVAM_OK)
            st = svam__round_incidence(S, m);
    }
    svam__free(S->ctx, contact);
    return st;
}

/* id as the exact tests should see it: a copy still at its origin's position is that
 * vertex (two ids at one point would look like a crossing). */
static uint64_t canonical(const svam__vec *splits, uint32_t base, uint32_t x)
{
    const edge_split *sp;
    if (x < base || x - base >= splits->len)
        return x;
    sp = &SVAM__VEC_AT(splits, edge_split, x - base);
    return sp->moved ? x : sp->origin;
}

/* 1 when vertex v of mesh k is a neighbour of the origin g or of another copy of g in
 * that mesh (an end of the contact edges, not a vertex of the sheet alone). */
static int on_other_sheet(const rstate *S, const svam__vec *splits, const edge_split *sp,
                          uint32_t v)
{
    const rmesh *m = &S->m[sp->k];
    uint32_t i;
    size_t s;
    for (s = 0; s <= splits->len; s++) {
        const edge_split *o = s < splits->len ? &SVAM__VEC_AT(splits, edge_split, s) : NULL;
        uint32_t w = o ? o->id : sp->origin;
        if (o && (o->id == sp->id || o->origin != sp->origin || o->k != sp->k))
            continue;
        for (i = m->off[w]; i < m->off[w + 1]; i++)
            if (svam__round_tri_has(m->T + 3 * (size_t)m->inc[i], v))
                return 1;
    }
    return 0;
}

/* 1 if the fan of copy sp, with it at p, is refused: a triangle of the fan that turns
 * (facing changes by more than 60 degrees) or becomes degenerate; a triangle of the fan
 * that crosses one of mesh k's triangles at the origin or at another copy of it (exact);
 * with strict, also a p not strictly behind (inside) every triangle of the fan. */
static int copy_blocked(const rstate *S, const svam__vec *splits, uint32_t base,
                        const edge_split *sp, const double *p, int strict)
{
    const rmesh *m = &S->m[sp->k];
    uint32_t i, j;
    size_t s;
    int c;
    for (i = m->off[sp->id]; i < m->off[sp->id + 1]; i++) {
        const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
        const double *A[3];
        double n0[3], n1[3];
        uint64_t ia[3];
        for (c = 0; c < 3; c++) {
            A[c] = f[c] == sp->id ? p : S->P + 3 * (size_t)f[c];
            ia[c] = f[c] == sp->id ? sp->id : canonical(splits, base, f[c]);
        }
        if (strict && !(svam_orient3d(S->P + 3 * (size_t)f[0], S->P + 3 * (size_t)f[1],
                                      S->P + 3 * (size_t)f[2], p) < 0))
            return 1;
        svam__round_tri_normal(S->P + 3 * (size_t)f[0], S->P + 3 * (size_t)f[1],
                               S->P + 3 * (size_t)f[2], n0);
        svam__round_tri_normal(A[0], A[1], A[2], n1);
        if (svam__collinear3(A[0], A[1], A[2]) ||
            !(n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] >
              0.5 * sqrt((n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]) *
                         (n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]))))
            return 1;
        /* the other sheets there: the triangles at g and at g's other copies */
        for (s = 0; s <= splits->len; s++) {
            const edge_split *o = s < splits->len ? &SVAM__VEC_AT(splits, edge_split, s) : NULL;
            uint32_t v = o ? o->id : sp->origin;
            if (o && (o->id == sp->id || o->origin != sp->origin || o->k != sp->k))
                continue;
            for (j = m->off[v]; j < m->off[v + 1]; j++) {
                const uint32_t *h = m->T + 3 * (size_t)m->inc[j];
                const double *B[3];
                uint64_t ib[3];
                if (svam__round_tri_has(h, sp->id))
                    continue;
                for (c = 0; c < 3; c++)
                    B[c] = S->P + 3 * (size_t)h[c], ib[c] = canonical(splits, base, h[c]);
                if (svam_tri_tri_improper(A, ia, B, ib))
                    return 1;
            }
        }
    }
    return 0;
}

enum { EDGE_DIRS = 3 };

/* Directions into the copy's own solid, best first: against its area-weighted normal,
 * against the sum of its unit normals (the bisector of a wedge whose two sides are
 * unequally triangulated), and towards the mean of its neighbours off the contact (into
 * a thin blade, whose normals nearly cancel). Zero where undefined. */
static void inward_directions(const rstate *S, const svam__vec *splits, const edge_split *sp,
                              double d[EDGE_DIRS][3])
{
    const rmesh *m = &S->m[sp->k];
    const double *pg = S->P + 3 * (size_t)sp->origin;
    uint32_t i, nn = 0;
    int c, k;
    memset(d, 0, sizeof(double) * 3 * EDGE_DIRS);
    for (i = m->off[sp->id]; i < m->off[sp->id + 1]; i++) {
        const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
        double q[3], l;
        svam__round_tri_normal(S->P + 3 * (size_t)f[0], S->P + 3 * (size_t)f[1],
                               S->P + 3 * (size_t)f[2], q);
        l = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
        for (c = 0; c < 3; c++) {
            d[0][c] -= q[c];
            d[1][c] -= l > 0 ? q[c] / l : 0;
        }
        for (k = 0; k < 3; k++) /* each neighbour twice (two triangles): the mean is alike */
            if (f[k] != sp->id && !on_other_sheet(S, splits, sp, f[k])) {
                for (c = 0; c < 3; c++)
                    d[2][c] += S->P[3 * (size_t)f[k] + c] - pg[c];
                nn++;
            }
    }
    for (k = 0; k < EDGE_DIRS; k++) {
        double l = sqrt(d[k][0] * d[k][0] + d[k][1] * d[k][1] + d[k][2] * d[k][2]);
        for (c = 0; c < 3; c++)
            d[k][c] = l > 0 && (k < 2 || nn) ? d[k][c] / l : 0;
    }
}

/* Each coordinate through a volatile float: with gcc 12.2 at -O2 (and, for the earlier
 * form, -O3) the plain loop `f[c] = (float)p[c]; p[c] = f[c];` left two of the three
 * coordinates unrounded (measured in the debugoptimized and coverage builds by
 * tests/geom/test_round.c's float-exactness check; valgrind saw no uninitialised read;
 * the cause was not traced further). The volatile store forces one conversion each. */
static void round_to_float(double p[3])
{
    int c;
    for (c = 0; c < 3; c++) {
        volatile float f = (float)p[c];
        p[c] = (double)f;
    }
}

svam_status svam__round_move_edge_copies(rstate *S, svam__vec *splits, size_t *moved)
{
    static const double steps[] = {4, 16, 64}; /* float (or double) ulps */
    uint32_t base;
    size_t k, s;
    svam_status st = SVAM_OK;
    if (splits->len == 0)
        return SVAM_OK;
    base = SVAM__VEC_AT(splits, edge_split, 0).id;
    for (k = 0; k < S->n && st == SVAM_OK; k++)
        st = svam__round_incidence(S, &S->m[k]);
    for (s = 0; s < splits->len && st == SVAM_OK; s++) {
        edge_split *sp = &SVAM__VEC_AT(splits, edge_split, s);
        const double *pg = S->P + 3 * (size_t)sp->origin;
        double d[EDGE_DIRS][3], mag, ulp, p[3];
        size_t j;
        int c, dir, strict;
        inward_directions(S, splits, sp, d);
        mag = fmax(fabs(pg[0]), fmax(fabs(pg[1]), fabs(pg[2])));
        ulp = S->to_float ? ldexp(1.0, (mag > 0 ? ilogb(mag) : -126) - 23)
                          : ldexp(1.0, (mag > 0 ? ilogb(mag) : -1022) - 52);
        /* strictly inside every triangle of the fan first (then the sheet only retreats
         * and cannot reach another solid); where the fan is not convex, any of these
         * moves that folds and crosses nothing */
        for (strict = 1; strict >= 0 && !sp->moved; strict--)
            for (dir = 0; dir < EDGE_DIRS && !sp->moved; dir++)
                for (j = 0; j < sizeof steps / sizeof steps[0] && !sp->moved; j++) {
                    for (c = 0; c < 3; c++)
                        p[c] = pg[c] + steps[j] * ulp * d[dir][c];
                    if (S->to_float)
                        round_to_float(p);
                    if ((p[0] == pg[0] && p[1] == pg[1] && p[2] == pg[2]) ||
                        copy_blocked(S, splits, base, sp, p, strict))
                        continue;
                    memcpy(S->P + 3 * (size_t)sp->id, p, sizeof p);
                    sp->moved = 1;
                    ++*moved;
                }
    }
    return st;
}
