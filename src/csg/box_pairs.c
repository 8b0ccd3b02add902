/* csg/box_pairs.c — every pair of overlapping boxes of the result's triangles, for the
 * exact check (check.c): one uniform grid of cells about the median box size, each box
 * in the cells it meets, each pair reported once (in the cell of its overlap's low
 * corner); boxes meeting more than 8 cells through a tree of their own (among themselves)
 * and the grid's cells (against the others).
 * Based on: uniform grids for broad-phase collision detection (Ericson, "Real-Time
 * Collision Detection", 2005, ch. 7). */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include <math.h>
#include <stdlib.h>

/* A uniform grid of cells of side 1/inv from lo (bits[k] bits of cell index on axis k). */
typedef struct cgrid {
    double lo[3], inv;
    int bits[3];
} cgrid;

typedef struct bgrid {
    svam_ctx *ctx;
    cgrid g;
    size_t n;
    const double *box;  /* #n×6 */
    const uint8_t *cls; /* #n classes (see svam__csg_box_pairs) */
    uint8_t *big;       /* #n: the box meets more than 8 cells (kept out of the cells) */
    uint32_t *c0;       /* #n×3 cell of the box's low corner, per axis */
    uint64_t *key;      /* #nk cell << 2 | class, sorted */
    uint32_t *val;      /* #nk box */
    uint8_t *mask;      /* #nk bit k: the cell is the one of the box's low corner on axis k */
    size_t nk;
    svam__bvh_pair_fn fn;
    void *user;
} bgrid;

/* Boxes t, u overlap: to fn unless both are of classes 0 and 1. */
static svam_status report(const bgrid *c, uint32_t t, uint32_t u)
{
    if (c->cls[t] + c->cls[u] == 1)
        return SVAM_OK;
    return c->fn(c->user, t, u);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The median of the boxes' largest extents, from a sample of at most 1024 (a few huge
 * triangles among many small ones must not make the cells huge). */
static double median_extent(const double *ob, size_t no)
{
    double e[1024];
    size_t i, n = 0, stride = no / 1024 + 1;
    int k;
    for (i = 0; i < no && n < 1024; i += stride, n++) {
        e[n] = 0.0;
        for (k = 0; k < 3; k++)
            if (ob[6 * i + 3 + k] - ob[6 * i + k] > e[n])
                e[n] = ob[6 * i + 3 + k] - ob[6 * i + k];
    }
    qsort(e, n, sizeof e[0], cmp_double);
    return n ? e[n / 2] : 0.0;
}

/* Cells of about the median box size over the boxes ob (#no×6), at most 2^20 per axis. */
static void cgrid_init(cgrid *g, const double *ob, size_t no)
{
    double hi[3], cell = median_extent(ob, no);
    size_t i;
    int k;
    for (k = 0; k < 3; k++) {
        g->lo[k] = HUGE_VAL;
        hi[k] = -HUGE_VAL;
    }
    for (i = 0; i < no; i++)
        for (k = 0; k < 3; k++) {
            if (ob[6 * i + k] < g->lo[k])
                g->lo[k] = ob[6 * i + k];
            if (ob[6 * i + 3 + k] > hi[k])
                hi[k] = ob[6 * i + 3 + k];
        }
    if (!(cell > 0.0))
        cell = 1.0;
    for (k = 0; k < 3; k++)
        while ((hi[k] - g->lo[k]) / cell >= 1048576.0)
            cell *= 2.0; /* at most 20 bits of cell index per axis */
    g->inv = 1.0 / cell;
    for (k = 0; k < 3; k++)
        for (g->bits[k] = 1; (uint64_t)((hi[k] - g->lo[k]) * g->inv) >> g->bits[k]; g->bits[k]++)
            ;
}

static uint32_t cgrid_index(const cgrid *g, double x, int k)
{
    return (uint32_t)((x - g->lo[k]) * g->inv);
}

static uint64_t cgrid_key(const cgrid *g, uint64_t x, uint64_t y, uint64_t z)
{
    return (x << g->bits[1] | y) << g->bits[2] | z;
}

/* Pairs of the entries p in [x0, x1) and q in [y0, y1) of one cell (q > p when the ranges
 * are the same), each reported in the cell that holds the low corner of the two boxes'
 * overlap: the one that is, on every axis, the low corner's cell of one of the two. */
static svam_status run_pairs(const bgrid *c, size_t x0, size_t x1, size_t y0, size_t y1)
{
    size_t p, q;
    for (p = x0; p < x1; p++) {
        uint32_t t = c->val[p];
        const double *bt = c->box + 6 * (size_t)t;
        unsigned mt = c->mask[p];
        for (q = y0 == x0 ? p + 1 : y0; q < y1; q++) {
            svam_status st;
            if ((mt | c->mask[q]) != 7 || !svam__csg_box_overlap(bt, c->box + 6 * (size_t)c->val[q]))
                continue;
            st = c->fn(c->user, t, c->val[q]); /* never of classes 0 and 1: see cell_pairs */
            if (st)
                return st;
        }
    }
    return SVAM_OK;
}

/* The pairs of one cell's run [a, b) (sorted by class): unchanged pieces of each input
 * among themselves and with the rounded ones, rounded ones among themselves. */
static svam_status cell_pairs(const bgrid *c, size_t a, size_t b)
{
    size_t e1 = a, e2;
    svam_status st;
    while (e1 < b && (c->key[e1] & 3) == 0)
        e1++;
    for (e2 = e1; e2 < b && (c->key[e2] & 3) == 1; e2++)
        ;
    st = run_pairs(c, a, e1, a, e1);
    if (!st)
        st = run_pairs(c, e1, e2, e1, e2);
    if (!st)
        st = run_pairs(c, e2, b, e2, b);
    if (!st)
        st = run_pairs(c, a, e2, e2, b);
    return st;
}

/* The end of the run of sorted keys of one cell that starts at a. */
static size_t run_end(const bgrid *c, size_t a)
{
    size_t b;
    for (b = a + 1; b < c->nk && c->key[b] >> 2 == c->key[a] >> 2; b++)
        ;
    return b;
}

/* Open-addressing table: cell -> its run [start, end) of the sorted keys. */
typedef struct run_table {
    uint64_t *cell; /* UINT64_MAX: empty */
    uint32_t *start, *end;
    size_t mask;
} run_table;

static size_t run_slot(const run_table *r, uint64_t cell)
{
    size_t h = (size_t)((cell * 0x9E3779B97F4A7C15ull) >> 20) & r->mask;
    while (r->cell[h] != cell && r->cell[h] != UINT64_MAX)
        h = (h + 1) & r->mask;
    return h;
}

static svam_status run_table_init(svam_ctx *ctx, run_table *r, size_t nruns)
{
    size_t size = 16;
    while (size < 2 * nruns)
        size *= 2;
    r->cell = (uint64_t *)svam__malloc_array(ctx, size, sizeof(uint64_t));
    r->start = (uint32_t *)svam__malloc_array(ctx, size, sizeof(uint32_t));
    r->end = (uint32_t *)svam__malloc_array(ctx, size, sizeof(uint32_t));
    r->mask = size - 1;
    if (!r->cell || !r->start || !r->end)
        return svam__nomem(ctx, "csg check");
    memset(r->cell, 0xff, size * sizeof(uint64_t));
    return SVAM_OK;
}

static void run_table_add(run_table *r, uint64_t cell, size_t a, size_t b)
{
    size_t h = run_slot(r, cell);
    r->cell[h] = cell;
    r->start[h] = (uint32_t)a;
    r->end[h] = (uint32_t)b;
}

/* A big triangle t (its box meets more than 8 cells) against the triangles in the cells,
 * through the cells its box meets (each pair in the cell of its overlap's low corner);
 * through a tree over all boxes (built once, *all) when they are more than the runs. */
typedef struct big_acc {
    const bgrid *c;
    uint32_t t;
} big_acc;

static svam_status on_big_hit(void *user, uint32_t u)
{
    big_acc *b = (big_acc *)user;
    return b->c->big[u] ? SVAM_OK : report(b->c, b->t, u);
}

static svam_status big_against_cells(const bgrid *c, const run_table *r, uint32_t t, svam__bvh *all)
{
    const double *bt = c->box + 6 * (size_t)t;
    uint32_t c1[3], x, y, z;
    uint64_t ncell = 1;
    const uint32_t *c0 = c->c0 + 3 * (size_t)t;
    svam_status st = SVAM_OK;
    int k;
    for (k = 0; k < 3; k++) {
        c1[k] = cgrid_index(&c->g, bt[3 + k], k);
        ncell *= (uint64_t)(c1[k] - c0[k] + 1);
    }
    if (ncell > r->mask) {
        big_acc ba;
        if (all->nnodes == 0)
            st = svam__bvh_build(c->ctx, c->box, c->n, all);
        ba.c = c;
        ba.t = t;
        return st ? st : svam__csg_bvh_query(c->ctx, all, bt, on_big_hit, &ba);
    }
    for (x = c0[0]; x <= c1[0]; x++)
        for (y = c0[1]; y <= c1[1]; y++)
            for (z = c0[2]; z <= c1[2]; z++) {
                size_t h = run_slot(r, cgrid_key(&c->g, x, y, z)), e;
                unsigned mt = (x == c0[0]) | (y == c0[1]) << 1 | (z == c0[2]) << 2;
                if (r->cell[h] == UINT64_MAX)
                    continue;
                for (e = r->start[h]; e < r->end[h] && !st; e++)
                    if ((mt | c->mask[e]) == 7 && svam__csg_box_overlap(bt, c->box + 6 * (size_t)c->val[e]))
                        st = report(c, t, c->val[e]);
                if (st)
                    return st;
            }
    return SVAM_OK;
}

/* Big triangles (leaves i < j of their tree) among themselves. */
typedef struct big_pairs_acc {
    const bgrid *c;
    const uint32_t *idx;
} big_pairs_acc;

static svam_status on_big_pair(void *user, uint32_t i, uint32_t j)
{
    const big_pairs_acc *b = (const big_pairs_acc *)user;
    return report(b->c, b->idx[i], b->idx[j]);
}

/* The nb big boxes among themselves and against the cells (runs: r). */
static svam_status big_pairs(bgrid *c, const run_table *r, size_t nb)
{
    size_t t;
    double *bb;
    uint32_t *idx;
    svam__bvh tree, all;
    big_pairs_acc acc;
    svam_status st = SVAM_OK;
    memset(&tree, 0, sizeof tree);
    memset(&all, 0, sizeof all);
    bb = (double *)svam__malloc_array(c->ctx, nb, 6 * sizeof(double));
    idx = (uint32_t *)svam__malloc_array(c->ctx, nb, sizeof(uint32_t));
    if (!bb || !idx)
        st = svam__nomem(c->ctx, "csg check");
    for (t = 0, nb = 0; t < c->n && !st; t++)
        if (c->big[t]) {
            memcpy(bb + 6 * nb, c->box + 6 * t, 6 * sizeof(double));
            idx[nb++] = (uint32_t)t;
        }
    if (!st)
        st = svam__bvh_build(c->ctx, bb, nb, &tree);
    acc.c = c;
    acc.idx = idx;
    if (!st)
        st = svam__bvh_self_pairs(c->ctx, &tree, on_big_pair, &acc);
    for (t = 0; t < nb && !st; t++)
        st = big_against_cells(c, r, idx[t], &all);
    svam__bvh_free(c->ctx, &tree);
    svam__bvh_free(c->ctx, &all);
    svam__free(c->ctx, bb);
    svam__free(c->ctx, idx);
    return st;
}

/* The cells' runs, then the big boxes. */
static svam_status grid_pairs(bgrid *c)
{
    svam_ctx *ctx = c->ctx;
    size_t nt = c->n, t, nk = 0, nb = 0, nruns = 0, a, b;
    run_table r;
    uint64_t zmask = ((uint64_t)1 << c->g.bits[2]) - 1, ymask = ((uint64_t)1 << c->g.bits[1]) - 1;
    svam_status st = SVAM_OK;
    for (t = 0; t < nt; t++) {
        const double *bt = c->box + 6 * t;
        uint64_t n = 1;
        int k;
        for (k = 0; k < 3; k++) {
            c->c0[3 * t + k] = cgrid_index(&c->g, bt[k], k);
            n *= (uint64_t)(cgrid_index(&c->g, bt[3 + k], k) - c->c0[3 * t + k] + 1);
        }
        c->big[t] = n > 8;
        nk += n > 8 ? 0 : n;
        nb += n > 8;
    }
    c->key = (uint64_t *)svam__malloc_array(ctx, nk ? nk : 1, sizeof(uint64_t));
    c->val = (uint32_t *)svam__malloc_array(ctx, nk ? nk : 1, sizeof(uint32_t));
    c->mask = (uint8_t *)svam__malloc_array(ctx, nk ? nk : 1, 1);
    if (!c->key || !c->val || !c->mask)
        return svam__nomem(ctx, "csg check");
    for (t = 0, nk = 0; t < nt; t++) {
        const uint32_t *c0 = c->c0 + 3 * t;
        uint32_t c1[3], x, y, z;
        int k;
        if (c->big[t])
            continue;
        for (k = 0; k < 3; k++)
            c1[k] = cgrid_index(&c->g, c->box[6 * t + 3 + k], k);
        for (x = c0[0]; x <= c1[0]; x++)
            for (y = c0[1]; y <= c1[1]; y++)
                for (z = c0[2]; z <= c1[2]; z++) {
                    c->key[nk] = cgrid_key(&c->g, x, y, z) << 2 | c->cls[t];
                    c->val[nk++] = (uint32_t)t;
                }
    }
    c->nk = nk;
    st = svam__radix_sort_u64(ctx, c->key, c->val, nk,
                              ((uint64_t)4 << (c->g.bits[0] + c->g.bits[1] + c->g.bits[2])) - 1);
    for (a = 0; a < nk && !st; a++) {
        uint64_t cell = c->key[a] >> 2;
        const uint32_t *c0 = c->c0 + 3 * (size_t)c->val[a];
        c->mask[a] = (uint8_t)((c0[0] == cell >> (c->g.bits[1] + c->g.bits[2])) |
                               (c0[1] == ((cell >> c->g.bits[2]) & ymask)) << 1 |
                               (c0[2] == (cell & zmask)) << 2);
        nruns += a == 0 || cell != c->key[a - 1] >> 2;
    }
    memset(&r, 0, sizeof r);
    if (!st && nb)
        st = run_table_init(ctx, &r, nruns);
    for (a = 0; a < nk && !st; a = b) {
        b = run_end(c, a);
        if (nb)
            run_table_add(&r, c->key[a] >> 2, a, b);
        st = cell_pairs(c, a, b);
    }
    if (!st && nb)
        st = big_pairs(c, &r, nb);
    svam__free(ctx, r.cell);
    svam__free(ctx, r.start);
    svam__free(ctx, r.end);
    return st;
}

svam_status svam__csg_box_pairs(svam_ctx *ctx, const double *box, const uint8_t *cls, size_t n,
                                svam__bvh_pair_fn fn, void *user)
{
    bgrid c;
    svam_status st;
    if (n < 2)
        return SVAM_OK;
    memset(&c, 0, sizeof c);
    c.ctx = ctx;
    c.n = n;
    c.box = box;
    c.cls = cls;
    c.fn = fn;
    c.user = user;
    c.big = (uint8_t *)svam__malloc_array(ctx, n, 1);
    c.c0 = (uint32_t *)svam__malloc_array(ctx, n, 3 * sizeof(uint32_t));
    if (!c.big || !c.c0)
        st = svam__nomem(ctx, "csg check");
    else {
        cgrid_init(&c.g, box, n);
        st = grid_pairs(&c);
    }
    svam__free(ctx, c.big);
    svam__free(ctx, c.c0);
    svam__free(ctx, c.key);
    svam__free(ctx, c.val);
    svam__free(ctx, c.mask);
    return st;
}
