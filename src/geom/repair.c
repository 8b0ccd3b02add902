/* geom/repair.c — the repairs a user asks for: exact and tolerance welding, dropping
 * degenerate/duplicate triangles and unused vertices, consistent and outward orientation.
 * Based on: grid-bucketed fixed-radius neighbour search (Bentley, Stanat & Williams 1977);
 * breadth-first orientation propagation over manifold edges; exact ray-parity nesting
 * (see diagnose.c). */
#include "internal.h"
#include <math.h>

/* working copy: V #nv×3, T #nt×3, both owned */
typedef struct work {
    double *V;
    uint32_t *T;
    size_t nv, nt;
} work;

void svam_repair_options_init(svam_repair_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
}

static svam_mesh as_mesh(const work *w)
{
    svam_mesh m;
    m.V = w->V;
    m.T = w->T;
    m.nv = w->nv;
    m.nt = w->nt;
    return m;
}

/* Renumber the vertices by target (#nv): target[i] == i keeps vertex i (in order),
 * target[i] < i merges it into that earlier kept vertex, SVAM_NONE drops it (the caller
 * guarantees no triangle uses it). nkeep = number of kept vertices. */
static svam_status renumber(svam_ctx *ctx, work *w, const uint32_t *target, size_t nkeep)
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
    st = renumber(ctx, w, vid, nu);
    svam__free(ctx, vid);
    svam__free(ctx, rep);
    if (st == SVAM_OK)
        *removed = nv0 - nu;
    return st;
}

/* ---- near weld ---------------------------------------------------------------------- */

typedef struct cell_index {
    int64_t *cell;   /* #nv×3 cell coordinates (cells of size 2·tol) */
    uint32_t *order; /* vertices sorted by cell (lexicographic), then index */
} cell_index;

static int cell_cmp(const int64_t *a, const int64_t *b)
{
    int k;
    for (k = 0; k < 3; k++)
        if (a[k] != b[k])
            return a[k] < b[k] ? -1 : 1;
    return 0;
}

/* first position in order whose cell is >= key */
static size_t cell_lower_bound(const cell_index *ci, size_t n, const int64_t *key)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (cell_cmp(ci->cell + 3 * (size_t)ci->order[mid], key) < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

static svam_status build_cells(svam_ctx *ctx, const work *w, double tol, cell_index *ci)
{
    uint64_t *keys;
    size_t i;
    int axis;
    svam_status st = SVAM_OK;
    ci->cell = (int64_t *)svam__malloc_array(ctx, w->nv, 3 * sizeof *ci->cell);
    ci->order = (uint32_t *)svam__malloc_array(ctx, w->nv, sizeof *ci->order);
    keys = (uint64_t *)svam__malloc_array(ctx, w->nv, sizeof *keys);
    if (!ci->cell || !ci->order || !keys) {
        svam__free(ctx, keys);
        return svam__nomem(ctx, "near weld");
    }
    for (i = 0; i < 3 * w->nv; i++) {
        double c = floor(w->V[i] / (2.0 * tol));
        if (!(fabs(c) < 4.0e18))
            st = svam__fail(ctx, SVAM_E_INVALID_ARG, "weld tolerance %g is too small for "
                            "coordinate %g of vertex %zu", tol, w->V[i], i / 3);
        else
            ci->cell[i] = (int64_t)c;
    }
    for (i = 0; i < w->nv; i++)
        ci->order[i] = (uint32_t)i;
    for (axis = 2; axis >= 0 && st == SVAM_OK; axis--) {
        for (i = 0; i < w->nv; i++)
            keys[i] = (uint64_t)ci->cell[3 * (size_t)ci->order[i] + (size_t)axis] ^
                      ((uint64_t)1 << 63);
        st = svam__radix_sort_u64(ctx, keys, ci->order, w->nv);
    }
    svam__free(ctx, keys);
    return st;
}

static double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* union every pair at distance <= tol; pairs lie in neighbouring cells of size 2·tol */
static void link_near(const work *w, const cell_index *ci, double tol, svam__uf *uf)
{
    size_t i, n = w->nv;
    for (i = 0; i < n; i++) {
        uint32_t v = ci->order[i];
        const int64_t *c = ci->cell + 3 * (size_t)v;
        int dx, dy;
        for (dx = -1; dx <= 1; dx++)
            for (dy = -1; dy <= 1; dy++) {
                int64_t lo[3], hi[3];
                size_t j;
                lo[0] = hi[0] = c[0] + dx;
                lo[1] = hi[1] = c[1] + dy;
                lo[2] = c[2] - 1;
                hi[2] = c[2] + 1;
                for (j = cell_lower_bound(ci, n, lo);
                     j < n && cell_cmp(ci->cell + 3 * (size_t)ci->order[j], hi) <= 0; j++) {
                    uint32_t u = ci->order[j];
                    if (u > v && dist2(w->V + 3 * (size_t)u, w->V + 3 * (size_t)v) <= tol * tol)
                        svam__uf_union(uf, u, v);
                }
            }
    }
}

/* Near weld: exact duplicates are grouped first (linear time), then the distinct
 * positions are clustered; a cluster keeps its smallest input index. */
static svam_status weld_near(svam_ctx *ctx, work *w, double tol, size_t *removed)
{
    cell_index ci = {NULL, NULL};
    svam__uf uf = {NULL, 0};
    work u = {NULL, NULL, 0, 0};
    uint32_t *vid = NULL, *rep = NULL;
    size_t i, nkeep = 0, nu = 0;
    svam_status st;
    if (!(tol > 0) || !isfinite(tol))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "weld tolerance must be positive and "
                          "finite (got %g)", tol);
    st = svam__weld_exact(ctx, w->V, w->nv, &vid, &rep, &nu);
    if (st == SVAM_OK) {
        u.nv = nu;
        u.V = (double *)svam__malloc_array(ctx, nu, 3 * sizeof *u.V);
        if (!u.V)
            st = svam__nomem(ctx, "near weld");
        for (i = 0; st == SVAM_OK && i < nu; i++)
            memcpy(u.V + 3 * i, w->V + 3 * (size_t)rep[i], 3 * sizeof *u.V);
    }
    if (st == SVAM_OK)
        st = build_cells(ctx, &u, tol, &ci);
    if (st == SVAM_OK)
        st = svam__uf_init(ctx, &uf, nu);
    if (st == SVAM_OK) {
        link_near(&u, &ci, tol, &uf);
        /* welded ids follow first occurrence, so the smallest root is the smallest index */
        for (i = 0; i < w->nv; i++) {
            vid[i] = rep[svam__uf_find(&uf, vid[i])];
            nkeep += vid[i] == i;
        }
        *removed = w->nv - nkeep;
        st = renumber(ctx, w, vid, nkeep);
        if (st != SVAM_OK)
            *removed = 0;
    }
    svam__uf_free(ctx, &uf);
    svam__free(ctx, ci.cell);
    svam__free(ctx, ci.order);
    svam__free(ctx, u.V);
    svam__free(ctx, vid);
    svam__free(ctx, rep);
    return st;
}

/* ---- dropping triangles and vertices ------------------------------------------------ */

/* remove triangles with drop[t] != 0, keeping order */
static void drop_triangles(work *w, const unsigned char *drop)
{
    size_t t, n = 0;
    for (t = 0; t < w->nt; t++)
        if (!drop[t]) {
            memmove(w->T + 3 * n, w->T + 3 * t, 3 * sizeof *w->T);
            n++;
        }
    w->nt = n;
}

static svam_status drop_degenerate(svam_ctx *ctx, work *w, size_t *removed)
{
    unsigned char *drop = (unsigned char *)svam__malloc_array(ctx, w->nt, 1);
    size_t t, n = 0;
    if (!drop)
        return svam__nomem(ctx, "repair");
    for (t = 0; t < w->nt; t++) {
        const uint32_t *f = w->T + 3 * t;
        /* collinear3 is also true for coincident vertices (a repeated vertex) */
        drop[t] = (unsigned char)svam__collinear3(w->V + 3 * (size_t)f[0], w->V + 3 * (size_t)f[1],
                                                  w->V + 3 * (size_t)f[2]);
        n += drop[t];
    }
    drop_triangles(w, drop);
    svam__free(ctx, drop);
    *removed = n;
    return SVAM_OK;
}

static svam_status drop_duplicates(svam_ctx *ctx, work *w, size_t *removed)
{
    svam_mesh m = as_mesh(w);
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
        drop_triangles(w, drop);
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
    st = renumber(ctx, w, target, nkeep);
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

static svam_status orient_outward(svam_ctx *ctx, work *w, const svam__topo *tp,
                                  svam_repair_report *rep)
{
    unsigned char *open = (unsigned char *)svam__calloc(ctx, tp->nshells, 1);
    int *sign = (int *)svam__malloc_array(ctx, tp->nshells, sizeof *sign);
    double *vol = (double *)svam__malloc_array(ctx, tp->nshells, sizeof *vol);
    svam_mesh m = as_mesh(w);
    uint32_t first_bad;
    size_t s, t;
    svam_status st;
    if (!open || !sign || !vol) {
        svam__free(ctx, open);
        svam__free(ctx, sign);
        svam__free(ctx, vol);
        return svam__nomem(ctx, "repair");
    }
    unjudgeable_shells(w, tp, open);
    st = svam__shell_volumes(ctx, &m, tp, vol, NULL);
    if (st == SVAM_OK)
        st = svam__shell_signs(ctx, &m, tp, open, vol, sign, &first_bad);
    if (st == SVAM_OK) {
        for (s = 0; s < tp->nshells; s++) {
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
    svam__free(ctx, sign);
    svam__free(ctx, vol);
    return st;
}

static svam_status orient(svam_ctx *ctx, work *w, unsigned flags, svam_repair_report *rep)
{
    svam_mesh m = as_mesh(w);
    svam__topo tp;
    svam_status st = svam__topo_build(ctx, &m, &tp);
    if (st != SVAM_OK)
        return st;
    if (flags & SVAM_REPAIR_ORIENT)
        st = orient_consistently(ctx, w, &tp, rep);
    if (st == SVAM_OK && (flags & SVAM_REPAIR_OUTWARD))
        st = orient_outward(ctx, w, &tp, rep);
    svam__topo_free(ctx, &tp);
    return st;
}

/* ---- driver ------------------------------------------------------------------------- */

static void log_counts(svam_ctx *ctx, const svam_repair_report *r)
{
    if (r->vertices_welded)
        svam__log(ctx, 0, "repair: welded %zu vertices with identical coordinates",
                  r->vertices_welded);
    if (r->vertices_welded_near)
        svam__log(ctx, 0, "repair: welded %zu vertices within the tolerance",
                  r->vertices_welded_near);
    if (r->degenerate_removed)
        svam__log(ctx, 0, "repair: dropped %zu degenerate triangles", r->degenerate_removed);
    if (r->duplicates_removed)
        svam__log(ctx, 0, "repair: dropped %zu duplicate triangles", r->duplicates_removed);
    if (r->triangles_flipped)
        svam__log(ctx, 0, "repair: flipped %zu triangles to orient shells consistently",
                  r->triangles_flipped);
    if (r->shells_nonorientable)
        svam__log(ctx, 1, "repair: %zu shells cannot be oriented consistently (left as found)",
                  r->shells_nonorientable);
    if (r->shells_flipped)
        svam__log(ctx, 0, "repair: flipped %zu inside-out shells", r->shells_flipped);
    if (r->shells_outward_skipped)
        svam__log(ctx, 1, "repair: %zu shells are open or inconsistent: their outside is "
                  "undefined, left as found", r->shells_outward_skipped);
    if (r->unreferenced_removed)
        svam__log(ctx, 0, "repair: dropped %zu unused vertices", r->unreferenced_removed);
}

static svam_status run_repairs(svam_ctx *ctx, work *w, const svam_repair_options *o,
                               svam_repair_report *r)
{
    svam_status st = SVAM_OK;
    if (o->flags & SVAM_REPAIR_WELD)
        st = weld_exact(ctx, w, &r->vertices_welded);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_WELD_NEAR))
        st = weld_near(ctx, w, o->weld_tolerance, &r->vertices_welded_near);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_DEGENERATE))
        st = drop_degenerate(ctx, w, &r->degenerate_removed);
    if (st == SVAM_OK && (o->flags & SVAM_REPAIR_DUPLICATES))
        st = drop_duplicates(ctx, w, &r->duplicates_removed);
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
    r.struct_size = sizeof r;
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!opt) {
        svam_repair_options_init(&defaults);
        opt = &defaults;
    }
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_repair_options"))
        return SVAM_E_INVALID_ARG;
    if (opt->flags & ~(unsigned)0x7F)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "unknown repair flags 0x%x", opt->flags);
    st = svam__mesh_validate(ctx, in);
    if (st != SVAM_OK)
        return st;
    w.nv = in->nv;
    w.nt = in->nt;
    w.V = (double *)svam__malloc_array(ctx, in->nv, 3 * sizeof *w.V);
    w.T = (uint32_t *)svam__malloc_array(ctx, in->nt, 3 * sizeof *w.T);
    if (!w.V || !w.T) {
        svam__free(ctx, w.V);
        svam__free(ctx, w.T);
        return svam__nomem(ctx, "repair");
    }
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
    log_counts(ctx, &r);
    out->V = w.V;
    out->T = w.T;
    out->nv = w.nv;
    out->nt = w.nt;
    if (rep)
        *rep = r;
    return SVAM_OK;
}
