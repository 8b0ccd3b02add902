/* csg/box_pairs.c — every pair of overlapping boxes of the result's triangles, for the
 * exact check (check.c): one uniform grid of cells about the median box size, each box
 * in the cells it meets (grouped by cell through a hash table of the cells met: no sort,
 * little memory), each pair reported once (in the cell of its overlap's low corner);
 * boxes meeting more than 8 cells through a tree of their own (among themselves) and the
 * grid's cells (against the others).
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
    uint32_t *val;      /* #nk box of each entry (a box in a cell it meets) */
    uint8_t *tag;       /* #nk corner bits | class << 3; corner bit k: the cell is, on axis
                           k, the one of the box's low corner */
    size_t nk;
    /* open-addressing table of the cells met: cell (UINT64_MAX: empty slot), its rank */
    uint64_t *cell;
    uint32_t *rank;
    uint32_t *run; /* #used+1: cell of rank r has the entries [run[r], run[r + 1]) */
    size_t slots_mask, used;
    int shift;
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

/* Cells somewhat larger than the median box over the boxes ob (#no×6), at most 2^20 per
 * axis (on bench (c) 1.4 times the median beat 1.0, 1.25 and 1.6 by 1-4%: fewer entries
 * and big boxes against a few more pairs per cell). */
static void cgrid_init(cgrid *g, const double *ob, size_t no)
{
    double hi[3], cell = 1.4 * median_extent(ob, no);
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

/* The cells' range of box b on each axis, [c0, c1]; the number of cells. */
static uint64_t cell_range(const cgrid *g, const double *b, uint32_t c0[3], uint32_t c1[3])
{
    uint64_t n = 1;
    int k;
    for (k = 0; k < 3; k++) {
        c0[k] = cgrid_index(g, b[k], k);
        c1[k] = cgrid_index(g, b[3 + k], k);
        n *= (uint64_t)(c1[k] - c0[k] + 1);
    }
    return n;
}

/* Bit k set when cell (x, y, z) is, on axis k, the cell of the low corner c0. */
static unsigned corner_bits(const uint32_t c0[3], uint32_t x, uint32_t y, uint32_t z)
{
    return (unsigned)(x == c0[0]) | (unsigned)(y == c0[1]) << 1 | (unsigned)(z == c0[2]) << 2;
}

/* The slot of cell in the table: where it is, or the empty one where it would go. */
static size_t cell_slot(const bgrid *c, uint64_t cell)
{
    size_t h = (size_t)((cell * 0x9E3779B97F4A7C15ull) >> c->shift);
    while (c->cell[h] != cell && c->cell[h] != UINT64_MAX)
        h = (h + 1) & c->slots_mask;
    return h;
}

/* A table of size slots (a power of two, at least 16), empty, with room in run[] for
 * as many cells. */
static svam_status table_alloc(bgrid *c, size_t size)
{
    int bits = 0;
    while (((size_t)1 << bits) < size)
        bits++;
    c->cell = (uint64_t *)svam__malloc_array(c->ctx, size, sizeof(uint64_t));
    c->rank = (uint32_t *)svam__malloc_array(c->ctx, size, sizeof(uint32_t));
    c->slots_mask = size - 1;
    c->shift = 64 - bits;
    if (!c->cell || !c->rank)
        return svam__nomem(c->ctx, "csg check");
    memset(c->cell, 0xff, size * sizeof(uint64_t));
    return SVAM_OK;
}

static void table_free(bgrid *c)
{
    svam__free(c->ctx, c->cell);
    svam__free(c->ctx, c->rank);
    c->cell = NULL;
    c->rank = NULL;
}

/* Twice the slots, at 70% load. */
static svam_status table_grow(bgrid *c)
{
    bgrid old = *c;
    size_t i, size = 2 * (old.slots_mask + 1);
    uint32_t *run = (uint32_t *)svam__realloc_array(c->ctx, c->run, size + 1, sizeof(uint32_t));
    svam_status st;
    if (!run)
        return svam__nomem(c->ctx, "csg check");
    c->run = old.run = run;
    st = table_alloc(c, size);
    if (st) {
        table_free(c);
        *c = old;
        return st;
    }
    for (i = 0; i <= old.slots_mask; i++)
        if (old.cell[i] != UINT64_MAX) {
            size_t h = cell_slot(c, old.cell[i]);
            c->cell[h] = old.cell[i];
            c->rank[h] = old.rank[i];
        }
    table_free(&old);
    return SVAM_OK;
}

/* Count one entry of cell (in run[] at its rank: the order boxes first meet the cells). */
static svam_status count_cell(bgrid *c, uint64_t cell)
{
    size_t h = cell_slot(c, cell);
    if (c->cell[h] == UINT64_MAX) {
        if (10 * (c->used + 1) > 7 * (c->slots_mask + 1)) {
            svam_status st = table_grow(c);
            if (st)
                return st;
            h = cell_slot(c, cell);
        }
        c->cell[h] = cell;
        c->rank[h] = (uint32_t)c->used;
        c->run[c->used++] = 0;
    }
    c->run[c->rank[h]]++;
    return SVAM_OK;
}

/* The entries: each small box once in every cell it meets, grouped by cell, by class
 * within a cell; cell r's entries [run[r], run[r + 1]), r its rank: neighbouring boxes'
 * cells come together, so do their entries. */
static svam_status fill_cells(bgrid *c)
{
    size_t t, r, pos = 0;
    uint32_t c0[3], c1[3], x, y, z;
    unsigned k;
    svam_status st = SVAM_OK;
    for (t = 0; t < c->n && !st; t++)
        if (!c->big[t]) {
            cell_range(&c->g, c->box + 6 * t, c0, c1);
            for (x = c0[0]; x <= c1[0] && !st; x++)
                for (y = c0[1]; y <= c1[1] && !st; y++)
                    for (z = c0[2]; z <= c1[2] && !st; z++)
                        st = count_cell(c, cgrid_key(&c->g, x, y, z));
        }
    if (st)
        return st;
    for (r = 0; r < c->used; r++) {
        uint32_t n = c->run[r];
        c->run[r] = (uint32_t)pos;
        pos += n;
    }
    c->val = (uint32_t *)svam__malloc_array(c->ctx, c->nk ? c->nk : 1, sizeof(uint32_t));
    c->tag = (uint8_t *)svam__malloc_array(c->ctx, c->nk ? c->nk : 1, 1);
    if (!c->val || !c->tag)
        return svam__nomem(c->ctx, "csg check");
    for (k = 0; k < 3; k++) /* class by class: each cell's entries come sorted by class */
        for (t = 0; t < c->n; t++)
            if (!c->big[t] && c->cls[t] == k) {
                cell_range(&c->g, c->box + 6 * t, c0, c1);
                for (x = c0[0]; x <= c1[0]; x++)
                    for (y = c0[1]; y <= c1[1]; y++)
                        for (z = c0[2]; z <= c1[2]; z++) {
                            uint32_t e = c->run[c->rank[cell_slot(c, cgrid_key(&c->g, x, y, z))]]++;
                            c->val[e] = (uint32_t)t;
                            c->tag[e] = (uint8_t)(corner_bits(c0, x, y, z) | k << 3);
                        }
            }
    for (r = c->used; r > 0; r--) /* run[r] was advanced to where run r + 1 starts */
        c->run[r] = c->run[r - 1];
    c->run[0] = 0;
    return SVAM_OK;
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
        unsigned mt = c->tag[p];
        for (q = y0 == x0 ? p + 1 : y0; q < y1; q++) {
            svam_status st;
            if (((mt | c->tag[q]) & 7) != 7 || !svam__csg_box_overlap(bt, c->box + 6 * (size_t)c->val[q]))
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
    while (e1 < b && c->tag[e1] >> 3 == 0)
        e1++;
    for (e2 = e1; e2 < b && c->tag[e2] >> 3 == 1; e2++)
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

/* A big box t (it meets more than 8 cells) against the boxes in the cells, through the
 * cells it meets (each pair in the cell of its overlap's low corner); through a tree over
 * all boxes (built once, *all) when those are more than the table's slots. */
typedef struct big_acc {
    const bgrid *c;
    uint32_t t;
} big_acc;

static svam_status on_big_hit(void *user, uint32_t u)
{
    big_acc *b = (big_acc *)user;
    return b->c->big[u] ? SVAM_OK : report(b->c, b->t, u);
}

static svam_status big_against_cells(const bgrid *c, uint32_t t, svam__bvh *all)
{
    const double *bt = c->box + 6 * (size_t)t;
    uint32_t c0[3], c1[3], x, y, z;
    svam_status st = SVAM_OK;
    if (cell_range(&c->g, bt, c0, c1) > c->slots_mask) {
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
                size_t h = cell_slot(c, cgrid_key(&c->g, x, y, z)), e;
                unsigned mt = corner_bits(c0, x, y, z);
                if (c->cell[h] == UINT64_MAX)
                    continue;
                for (e = c->run[c->rank[h]]; e < c->run[c->rank[h] + 1] && !st; e++)
                    if (((mt | c->tag[e]) & 7) == 7 && svam__csg_box_overlap(bt, c->box + 6 * (size_t)c->val[e]))
                        st = report(c, t, c->val[e]);
                if (st)
                    return st;
            }
    return SVAM_OK;
}

/* Big boxes (leaves i < j of their tree) among themselves. */
typedef struct big_pairs_acc {
    const bgrid *c;
    const uint32_t *idx;
} big_pairs_acc;

static svam_status on_big_pair(void *user, uint32_t i, uint32_t j)
{
    const big_pairs_acc *b = (const big_pairs_acc *)user;
    return report(b->c, b->idx[i], b->idx[j]);
}

/* The nb big boxes among themselves and against the cells. */
static svam_status big_pairs(bgrid *c, size_t nb)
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
        st = big_against_cells(c, idx[t], &all);
    svam__bvh_free(c->ctx, &tree);
    svam__bvh_free(c->ctx, &all);
    svam__free(c->ctx, bb);
    svam__free(c->ctx, idx);
    return st;
}

/* The cells' runs, then the big boxes. */
static svam_status grid_pairs(bgrid *c)
{
    size_t t, nb = 0, size = 16, i;
    uint32_t c0[3], c1[3];
    svam_status st;
    for (t = 0; t < c->n; t++) {
        uint64_t n = cell_range(&c->g, c->box + 6 * t, c0, c1);
        c->big[t] = n > 8;
        c->nk += n > 8 ? 0 : n;
        nb += n > 8;
    }
    if (c->nk > UINT32_MAX)
        return svam__fail(c->ctx, SVAM_E_LIMIT, "csg check: too many triangles (%zu cell entries)", c->nk);
    while (size < c->n / 4)
        size *= 2;
    c->run = (uint32_t *)svam__malloc_array(c->ctx, size + 1, sizeof(uint32_t));
    st = c->run ? table_alloc(c, size) : svam__nomem(c->ctx, "csg check");
    if (!st)
        st = fill_cells(c);
    for (i = 0; i < c->used && !st; i++)
        st = cell_pairs(c, c->run[i], c->run[i + 1]);
    if (!st && nb)
        st = big_pairs(c, nb);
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
    if (!c.big)
        st = svam__nomem(ctx, "csg check");
    else {
        cgrid_init(&c.g, box, n);
        st = grid_pairs(&c);
    }
    svam__free(ctx, c.big);
    table_free(&c);
    svam__free(ctx, c.val);
    svam__free(ctx, c.tag);
    svam__free(ctx, c.run);
    return st;
}
