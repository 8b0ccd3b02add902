/* geom/repair.c — the repairs a user asks for: the driver (order, options, report), exact
 * welding, dropping repeated-vertex/duplicate triangles and unused vertices, consistent
 * and outward orientation. (Near welding and T-junctions: repair_weld.c; zero-area
 * triangles: repair_degenerate.c; holes: repair_holes.c.)
 * Based on: breadth-first orientation propagation over manifold edges; exact ray-parity
 * nesting (see diagnose.c). */
#include "internal.h"
#include <math.h>
#include <stdarg.h>
#include <stdio.h>

typedef svam__rmesh work;

void svam_repair_options_init(svam_repair_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
    opt->weld_fraction = 1e-3;
    opt->max_hole_edges = 100;
}

svam_mesh svam__rmesh_view(const svam__rmesh *w)
{
    svam_mesh m;
    m.V = w->V;
    m.T = w->T;
    m.nv = w->nv;
    m.nt = w->nt;
    return m;
}

static svam_status grow(svam_ctx *ctx, void **p, size_t *cap, size_t need, size_t elem)
{
    size_t n = *cap;
    void *q;
    if (need <= n)
        return SVAM_OK;
    n = n + n / 2 > need ? n + n / 2 : need;
    q = svam__realloc_array(ctx, *p, n, elem);
    if (!q)
        return svam__nomem(ctx, "repair");
    *p = q;
    *cap = n;
    return SVAM_OK;
}

svam_status svam__rmesh_reserve(svam_ctx *ctx, svam__rmesh *w, size_t nv, size_t nt)
{
    svam_status st = grow(ctx, (void **)&w->V, &w->vcap, nv, 3 * sizeof *w->V);
    return st ? st : grow(ctx, (void **)&w->T, &w->tcap, nt, 3 * sizeof *w->T);
}

svam_status svam__rmesh_renumber(svam_ctx *ctx, svam__rmesh *w, const uint32_t *target,
                                 size_t nkeep)
{
    double *V2 = (double *)svam__malloc_array(ctx, nkeep, 3 * sizeof *V2);
    uint32_t *newid = (uint32_t *)svam__malloc_array(ctx, w->nv, sizeof *newid);
    size_t i, n = 0;
    if (!V2 || !newid) {
        svam__free(ctx, V2);
        svam__free(ctx, newid);
        return svam__nomem(ctx, "repair");
    }
    for (i = 0; i < w->nv; i++) {
        if (target[i] == i) {
            memcpy(V2 + 3 * n, w->V + 3 * i, 3 * sizeof *V2);
            newid[i] = (uint32_t)n++;
        } else if (target[i] != SVAM_NONE) {
            newid[i] = newid[target[i]];
        } else {
            newid[i] = SVAM_NONE;
        }
    }
    for (i = 0; i < 3 * w->nt; i++)
        w->T[i] = newid[w->T[i]];
    svam__free(ctx, newid);
    svam__free(ctx, w->V);
    w->V = V2;
    w->nv = n;
    w->vcap = nkeep;
    return SVAM_OK;
}

static svam_status weld_exact(svam_ctx *ctx, work *w, size_t *removed)
{
    uint32_t *vid, *rep;
    size_t nu, i, nv0 = w->nv;
    svam_status st = svam__weld_exact(ctx, w->V, w->nv, &vid, &rep, &nu);
    if (st != SVAM_OK)
        return st;
    for (i = 0; i < w->nv; i++)
        vid[i] = rep[vid[i]]; /* target: the smallest index with these coordinates */
    st = svam__rmesh_renumber(ctx, w, vid, nu);
    svam__free(ctx, vid);
    svam__free(ctx, rep);
    if (st == SVAM_OK)
        *removed = nv0 - nu;
    return st;
}

/* ---- dropping triangles and vertices ------------------------------------------------ */

void svam__rmesh_drop(svam__rmesh *w, const unsigned char *drop)
{
    size_t t, n = 0;
    for (t = 0; t < w->nt; t++)
        if (!drop[t]) {
            memmove(w->T + 3 * n, w->T + 3 * t, 3 * sizeof *w->T);
            n++;
        }
    w->nt = n;
}

static int same_point(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

static svam_status drop_degenerate(svam_ctx *ctx, work *w, size_t *removed)
{
    unsigned char *drop = (unsigned char *)svam__malloc_array(ctx, w->nt, 1);
    size_t t, n = 0;
    if (!drop)
        return svam__nomem(ctx, "repair");
    for (t = 0; t < w->nt; t++) {
        const double *a = w->V + 3 * (size_t)w->T[3 * t], *b = w->V + 3 * (size_t)w->T[3 * t + 1],
                     *c = w->V + 3 * (size_t)w->T[3 * t + 2];
        /* a repeated position: the triangle has no edge the topology counts, so dropping
           it opens nothing (zero-area ones with distinct corners are flipped instead) */
        drop[t] = (unsigned char)(same_point(a, b) || same_point(b, c) || same_point(c, a));
        n += drop[t];
    }
    svam__rmesh_drop(w, drop);
    svam__free(ctx, drop);
    *removed = n;
    return SVAM_OK;
}

static svam_status drop_duplicates(svam_ctx *ctx, work *w, size_t *removed)
{
    svam_mesh m = svam__rmesh_view(w);
    svam__topo tp;
    uint32_t *dup_of;
    unsigned char *drop;
    size_t t, n = 0;
    svam_status st = svam__topo_build(ctx, &m, &tp);
    if (st != SVAM_OK)
        return st;
    dup_of = (uint32_t *)svam__malloc_array(ctx, w->nt, sizeof *dup_of);
    drop = (unsigned char *)svam__malloc_array(ctx, w->nt, 1);
    if (!dup_of || !drop)
        st = svam__nomem(ctx, "repair");
    else
        st = svam__find_duplicates(ctx, &tp, dup_of);
    if (st == SVAM_OK) {
        for (t = 0; t < w->nt; t++) {
            drop[t] = dup_of[t] != SVAM_NONE;
            n += drop[t];
        }
        svam__rmesh_drop(w, drop);
        *removed = n;
    }
    svam__free(ctx, dup_of);
    svam__free(ctx, drop);
    svam__topo_free(ctx, &tp);
    return st;
}

static svam_status drop_unreferenced(svam_ctx *ctx, work *w, size_t *removed)
{
    uint32_t *target = (uint32_t *)svam__malloc_array(ctx, w->nv, sizeof *target);
    size_t i, nkeep = 0, nv0 = w->nv;
    svam_status st;
    if (!target)
        return svam__nomem(ctx, "repair");
    for (i = 0; i < w->nv; i++)
        target[i] = SVAM_NONE;
    for (i = 0; i < 3 * w->nt; i++)
        target[w->T[i]] = w->T[i];
    for (i = 0; i < w->nv; i++)
        nkeep += target[i] != SVAM_NONE;
    st = svam__rmesh_renumber(ctx, w, target, nkeep);
    if (st == SVAM_OK)
        *removed = nv0 - nkeep;
    svam__free(ctx, target);
    return st;
}

/* ---- orientation -------------------------------------------------------------------- */

static void flip_triangle(uint32_t *f)
{
    uint32_t x = f[1];
    f[1] = f[2];
    f[2] = x;
}

/* edge_of[h] (#3nt) = edge of half-edge h (SVAM_NONE for cdeg triangles) */
static svam_status edge_index(svam_ctx *ctx, const svam__topo *tp, uint32_t **out)
{
    size_t e, i;
    uint32_t *edge_of = (uint32_t *)svam__malloc_array(ctx, tp->nt, 3 * sizeof *edge_of);
    *out = edge_of;
    if (!edge_of)
        return svam__nomem(ctx, "repair");
    for (i = 0; i < 3 * tp->nt; i++)
        edge_of[i] = SVAM_NONE;
    for (e = 0; e < tp->ne; e++)
        for (i = tp->edge[e]; i < tp->edge[e + 1]; i++)
            edge_of[tp->he[i]] = (uint32_t)e;
    return SVAM_OK;
}

/* direction of half-edge h after flips: 1 if it runs from the smaller welded id */
static int he_dir(const svam__topo *tp, const unsigned char *flip, uint32_t h)
{
    return (SVAM__HE_FROM(tp, h) < SVAM__HE_TO(tp, h)) ^ flip[h / 3];
}

typedef struct orient_state {
    const svam__topo *tp;
    const uint32_t *edge_of;
    unsigned char *flip, *seen, *bad; /* #nt, #nt, #nshells */
    uint32_t *queue;                  /* #nt */
} orient_state;

/* BFS from seed over edges with exactly two uses; seed keeps its orientation. */
static void orient_shell(orient_state *o, uint32_t seed)
{
    const svam__topo *tp = o->tp;
    size_t head = 0, tail = 0;
    o->queue[tail++] = seed;
    o->seen[seed] = 1;
    while (head < tail) {
        uint32_t t = o->queue[head++];
        int k;
        for (k = 0; k < 3; k++) {
            uint32_t h = 3 * t + (uint32_t)k, e = o->edge_of[h], h2, t2;
            int want;
            if (tp->edge[e + 1] - tp->edge[e] != 2)
                continue;
            h2 = tp->he[tp->edge[e]] == h ? tp->he[tp->edge[e] + 1] : tp->he[tp->edge[e]];
            t2 = h2 / 3;
            /* consistent neighbours traverse the shared edge in opposite directions */
            want = !he_dir(tp, o->flip, h);
            if (!o->seen[t2]) {
                o->seen[t2] = 1;
                o->flip[t2] = (unsigned char)(((SVAM__HE_FROM(tp, h2) < SVAM__HE_TO(tp, h2))) != want);
                o->queue[tail++] = t2;
            } else if (he_dir(tp, o->flip, h2) != want) {
                o->bad[tp->shell[t]] = 1;
            }
        }
    }
}

static svam_status orient_consistently(svam_ctx *ctx, work *w, const svam__topo *tp,
                                       svam_repair_report *rep)
{
    orient_state o;
    size_t t, s;
    svam_status st = edge_index(ctx, tp, (uint32_t **)&o.edge_of);
    if (st != SVAM_OK)
        return st;
    o.tp = tp;
    o.flip = (unsigned char *)svam__calloc(ctx, tp->nt, 1);
    o.seen = (unsigned char *)svam__calloc(ctx, tp->nt, 1);
    o.bad = (unsigned char *)svam__calloc(ctx, tp->nshells, 1);
    o.queue = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *o.queue);
    if (!o.flip || !o.seen || !o.bad || !o.queue) {
        st = svam__nomem(ctx, "repair");
    } else {
        for (t = 0; t < tp->nt; t++)
            if (!tp->cdeg[t] && !o.seen[t])
                orient_shell(&o, (uint32_t)t);
        for (s = 0; s < tp->nshells; s++)
            rep->shells_nonorientable += o.bad[s];
        for (t = 0; t < tp->nt; t++)
            if (o.flip[t] && !o.bad[tp->shell[t]]) {
                flip_triangle(w->T + 3 * t);
                rep->triangles_flipped++;
            }
    }
    svam__free(ctx, (void *)o.edge_of);
    svam__free(ctx, o.flip);
    svam__free(ctx, o.seen);
    svam__free(ctx, o.bad);
    svam__free(ctx, o.queue);
    return st;
}

/* shells with a boundary edge or a misoriented edge cannot be judged inside/outside */
static void unjudgeable_shells(const work *w, const svam__topo *tp, unsigned char *open)
{
    size_t e;
    for (e = 0; e < tp->ne; e++) {
        uint32_t i0 = tp->edge[e], n = tp->edge[e + 1] - i0, h0 = tp->he[i0];
        int misoriented = 0;
        if (n == 2) {
            /* directions from the (possibly flipped) working triangles */
            uint32_t h1 = tp->he[i0 + 1];
            const uint32_t *f0 = w->T + 3 * (size_t)(h0 / 3), *f1 = w->T + 3 * (size_t)(h1 / 3);
            int k0, k1, d0 = 0, d1 = 0;
            uint32_t a = SVAM__HE_FROM(tp, h0), b = SVAM__HE_TO(tp, h0);
            for (k0 = 0; k0 < 3; k0++)
                if (tp->vid[f0[k0]] == a && tp->vid[f0[(k0 + 1) % 3]] == b)
                    d0 = 1;
            for (k1 = 0; k1 < 3; k1++)
                if (tp->vid[f1[k1]] == a && tp->vid[f1[(k1 + 1) % 3]] == b)
                    d1 = 1;
            misoriented = d0 == d1;
        }
        if (n == 1 || misoriented)
            open[tp->shell[h0 / 3]] = 1;
    }
}

/* cross[s] (#nshells) = 1 for shells with a triangle crossing a triangle of another
 * shell (exact): overlapping solids, whose nesting is not defined */
static svam_status crossing_shells(svam_ctx *ctx, const work *w, const svam__topo *tp,
                                   unsigned char *cross)
{
    svam_mesh m = svam__rmesh_view(w);
    svam_mesh_report r;
    svam__vec pairs;
    size_t i;
    svam_status st;
    svam__vec_init(&pairs, 2 * sizeof(uint32_t));
    st = svam__mesh_diagnose_listing(ctx, &m, &r, &pairs);
    for (i = 0; st == SVAM_OK && i < pairs.len; i++) {
        const uint32_t *p = (const uint32_t *)pairs.data + 2 * i;
        uint32_t s0 = tp->shell[p[0]], s1 = tp->shell[p[1]];
        if (s0 != s1 && s0 != SVAM_NONE && s1 != SVAM_NONE)
            cross[s0] = cross[s1] = 1;
    }
    svam__vec_free(ctx, &pairs);
    return st;
}

static svam_status orient_outward(svam_ctx *ctx, work *w, const svam__topo *tp, unsigned flags,
                                  svam_repair_report *rep)
{
    unsigned char *open = (unsigned char *)svam__calloc(ctx, tp->nshells + 1, 1);
    unsigned char *cross = (unsigned char *)svam__calloc(ctx, tp->nshells + 1, 1);
    int *sign = (int *)svam__malloc_array(ctx, tp->nshells + 1, sizeof *sign);
    double *vol = (double *)svam__malloc_array(ctx, tp->nshells + 1, sizeof *vol);
    svam_mesh m = svam__rmesh_view(w);
    uint32_t first_bad;
    size_t s, t;
    svam_status st = SVAM_OK;
    if (!open || !sign || !vol || !cross)
        st = svam__nomem(ctx, "repair");
    if (st == SVAM_OK) {
        unjudgeable_shells(w, tp, open);
        st = svam__shell_volumes(ctx, &m, tp, vol, NULL);
    }
    if (st == SVAM_OK)
        st = svam__shell_signs(ctx, &m, tp, open, vol, sign, &first_bad);
    if (st == SVAM_OK && (flags & SVAM_REPAIR_UNION) && tp->nshells > 1)
        st = crossing_shells(ctx, w, tp, cross);
    if (st == SVAM_OK) {
        for (s = 0; s < tp->nshells; s++) {
            if (cross[s] && !open[s]) { /* a solid of its own: positive */
                sign[s] = vol[s] > 0 ? 1 : vol[s] < 0 ? -1 : 0;
                rep->shells_crossing++;
            }
            if (open[s] || sign[s] == 0)
                rep->shells_outward_skipped++;
            else if (sign[s] < 0)
                rep->shells_flipped++;
        }
        for (t = 0; t < w->nt; t++) {
            s = tp->shell[t];
            if (s != SVAM_NONE && !open[s] && sign[s] < 0)
                flip_triangle(w->T + 3 * t);
        }
    }
    svam__free(ctx, open);
    svam__free(ctx, cross);
    svam__free(ctx, sign);
    svam__free(ctx, vol);
    return st;
}

static svam_status orient(svam_ctx *ctx, work *w, unsigned flags, svam_repair_report *rep)
{
    svam_mesh m = svam__rmesh_view(w);
    svam__topo tp;
    svam_status st = svam__topo_build(ctx, &m, &tp);
    if (st != SVAM_OK)
        return st;
    if (flags & SVAM_REPAIR_ORIENT)
        st = orient_consistently(ctx, w, &tp, rep);
    if (st == SVAM_OK && (flags & SVAM_REPAIR_OUTWARD))
        st = orient_outward(ctx, w, &tp, flags, rep);
    svam__topo_free(ctx, &tp);
    return st;
}

/* ---- driver ------------------------------------------------------------------------- */

/* append to buf (size) at *len, keeping it NUL-terminated */
static void put(char *buf, size_t size, size_t *len, const char *fmt, ...) SVAM__PRINTF(4, 5);
static void put(char *buf, size_t size, size_t *len, const char *fmt, ...)
{
    va_list ap;
    int n;
    if (*len + 1 >= size)
        return;
    va_start(ap, fmt);
    n = vsnprintf(buf + *len, size - *len, fmt, ap);
    va_end(ap);
    if (n > 0)
        *len = *len + (size_t)n < size ? *len + (size_t)n : size - 1;
}

void svam_repair_report_describe(const svam_repair_report *r, char *buf, size_t size)
{
    size_t len = 0, i;
    const char *sep = "";
#define ITEM(cond, ...)                                  \
    do {                                                 \
        if (cond) {                                      \
            put(buf, size, &len, "%s", sep);             \
            put(buf, size, &len, __VA_ARGS__);           \
            sep = "; ";                                  \
        }                                                \
    } while (0)
    if (!size)
        return;
    buf[0] = '\0';
    ITEM(r->vertices_welded, "welded %zu vertices with identical coordinates", r->vertices_welded);
    ITEM(r->vertices_welded_near, "welded %zu vertices within %.3g", r->vertices_welded_near,
         r->weld_tolerance_used);
    ITEM(r->tjunctions_split, "split %zu edges at T-junctions within %.3g", r->tjunctions_split,
         r->tjunction_tolerance_used);
    ITEM(r->degenerate_removed, "dropped %zu triangles with a repeated vertex",
         r->degenerate_removed);
    ITEM(r->duplicates_removed, "dropped %zu duplicate triangles", r->duplicates_removed);
    if (r->holes_found) {
        size_t lo = SIZE_MAX, hi = 0, nleft = 0;
        for (i = 0; i < r->nholes_listed; i++)
            if (r->hole[i].filled == 1) {
                lo = r->hole[i].edges < lo ? r->hole[i].edges : lo;
                hi = r->hole[i].edges > hi ? r->hole[i].edges : hi;
            }
        ITEM(1, "filled %zu of %zu holes", r->holes_filled, r->holes_found);
        if (r->holes_filled)
            put(buf, size, &len, " (%zu..%zu edges, %zu triangles, area %.4g%s)", lo, hi,
                r->hole_triangles_added, r->hole_area_added,
                r->holes_crossing ? ", some crossing the mesh, for the union" : "");
        for (i = 0; i < r->nholes_listed && nleft < 4; i++)
            if (r->hole[i].filled != 1)
                put(buf, size, &len, "%s%zu edges %s", nleft++ ? ", " : "; left: ",
                    r->hole[i].edges, r->hole[i].filled == 0 ? "too large" : "would cross");
        if (r->holes_found - r->holes_filled > nleft && nleft)
            put(buf, size, &len, ", ...");
    }
    ITEM(r->degenerate_flipped, "flipped %zu zero-area triangles away", r->degenerate_flipped);
    ITEM(r->degenerate_collapsed, "collapsed %zu zero-area triangles", r->degenerate_collapsed);
    ITEM(r->degenerate_left, "%zu zero-area triangles left (no flip or collapse allowed)",
         r->degenerate_left);
    ITEM(r->triangles_flipped, "flipped %zu triangles to orient shells consistently",
         r->triangles_flipped);
    ITEM(r->shells_nonorientable, "%zu shells cannot be oriented", r->shells_nonorientable);
    ITEM(r->shells_crossing, "oriented %zu crossing shells as solids", r->shells_crossing);
    ITEM(r->shells_flipped, "flipped %zu inside-out shells", r->shells_flipped);
    ITEM(r->shells_outward_skipped, "%zu shells open or inconsistent, left as found",
         r->shells_outward_skipped);
    ITEM(r->unreferenced_removed, "dropped %zu unused vertices", r->unreferenced_removed);
    ITEM(len == 0, "nothing to repair");
#undef ITEM
}

static svam_status check_options(svam_ctx *ctx, const svam_repair_options *o)
{
    if (svam__options_check(ctx, o, sizeof *o, "svam_repair_options"))
        return SVAM_E_INVALID_ARG;
    if (o->flags & ~(unsigned)0x3FF)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "unknown repair flags 0x%x", o->flags);
    if (!(o->weld_tolerance >= 0) || !isfinite(o->weld_tolerance))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "weld tolerance must be positive and "
                          "finite, or 0 for automatic (got %g)", o->weld_tolerance);
    if (!(o->weld_fraction > 0 && o->weld_fraction <= 0.5))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "weld_fraction must be in (0, 0.5] (got %g)",
                          o->weld_fraction);
    if (!(o->flat_tolerance >= 0) || !isfinite(o->flat_tolerance))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "flat tolerance must be >= 0 and finite "
                          "(got %g)", o->flat_tolerance);
    if (o->max_hole_edges < 3 || o->max_hole_edges > 1000)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "max_hole_edges must be 3..1000 (got %zu)",
                          o->max_hole_edges);
    return SVAM_OK;
}

static svam_status boundary_edges(svam_ctx *ctx, const work *w, size_t *n)
{
    svam_mesh m = svam__rmesh_view(w);
    svam__topo tp;
    size_t e;
    svam_status st = svam__topo_build(ctx, &m, &tp);
    *n = 0;
    for (e = 0; st == SVAM_OK && e < tp.ne; e++)
        *n += tp.edge[e + 1] - tp.edge[e] == 1;
    svam__topo_free(ctx, &tp);
    return st;
}

/* T-junctions at tol; with the automatic tolerance, cracks still open get 10 and then 30
 * times that: two tessellations of one curved edge (a CAD face and its neighbour sampled
 * differently) leave gaps as wide as the chords' sagitta, far above a weld's hair. Only
 * boundary edges are split, at boundary vertices: closed parts are not touched. */
static svam_status tjunctions(svam_ctx *ctx, work *w, double tol, int ladder,
                              svam_repair_report *r)
{
    static const double step[3] = {1, 10, 30};
    size_t open = 1;
    int i;
    svam_status st = SVAM_OK;
    for (i = 0; i < (ladder ? 3 : 1) && open && st == SVAM_OK; i++) {
        st = svam__repair_tjunctions(ctx, w, tol * step[i], r);
        r->tjunction_tolerance_used = tol * step[i];
        if (st == SVAM_OK && ladder)
            st = boundary_edges(ctx, w, &open);
    }
    return st;
}

static svam_status run_repairs(svam_ctx *ctx, work *w, const svam_repair_options *o,
                               svam_repair_report *r)
{
    svam_status st = SVAM_OK;
    double tol = 0;
    if (o->flags & SVAM_REPAIR_WELD)
        st = weld_exact(ctx, w, &r->vertices_welded);
    if (st == SVAM_OK && (o->flags & (SVAM_REPAIR_WELD_NEAR | SVAM_REPAIR_TJUNCTIONS)))
        st = svam__repair_tolerance(ctx, w, o, &tol);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_WELD_NEAR) && tol > 0)
        st = svam__repair_weld_near(ctx, w, tol, r);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_TJUNCTIONS))
        st = tjunctions(ctx, w, tol, o->weld_tolerance == 0, r);
    r->weld_tolerance_used = tol;
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_DEGENERATE))
        st = drop_degenerate(ctx, w, &r->degenerate_removed);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_DUPLICATES))
        st = drop_duplicates(ctx, w, &r->duplicates_removed);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_HOLES))
        st = svam__repair_holes(ctx, w, o->max_hole_edges, (o->flags & SVAM_REPAIR_UNION) != 0, r);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_DEGENERATE))
        st = svam__repair_zero_area(ctx, w, o->flat_tolerance, r);
    if (st == SVAM_OK && (o->flags & (SVAM_REPAIR_ORIENT | SVAM_REPAIR_OUTWARD)))
        st = orient(ctx, w, o->flags, r);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_UNREFERENCED))
        st = drop_unreferenced(ctx, w, &r->unreferenced_removed);
    return st;
}

svam_status svam_mesh_repair(svam_ctx *ctx, const svam_mesh *in, const svam_repair_options *opt,
                             svam_mesh *out, svam_repair_report *rep)
{
    svam_repair_options defaults;
    svam_repair_report r;
    work w;
    svam_status st;
    memset(out, 0, sizeof *out);
    memset(&r, 0, sizeof r);
    memset(&w, 0, sizeof w);
    r.struct_size = sizeof r;
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!opt) {
        svam_repair_options_init(&defaults);
        opt = &defaults;
    }
    st = check_options(ctx, opt);
    if (st == SVAM_OK)
        st = svam__mesh_validate(ctx, in);
    if (st != SVAM_OK)
        return st;
    st = svam__rmesh_reserve(ctx, &w, in->nv + 1, in->nt + 1);
    if (st != SVAM_OK) {
        svam__free(ctx, w.V);
        svam__free(ctx, w.T);
        return st;
    }
    w.nv = in->nv;
    w.nt = in->nt;
    if (in->nv)
        memcpy(w.V, in->V, 3 * in->nv * sizeof *w.V);
    if (in->nt)
        memcpy(w.T, in->T, 3 * in->nt * sizeof *w.T);
    st = run_repairs(ctx, &w, opt, &r);
    if (st != SVAM_OK) {
        svam__free(ctx, w.V);
        svam__free(ctx, w.T);
        return st;
    }
    out->V = w.V;
    out->T = w.T;
    out->nv = w.nv;
    out->nt = w.nt;
    if (rep)
        *rep = r;
    return SVAM_OK;
}
