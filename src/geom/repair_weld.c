/* geom/repair_weld.c — welding within a tolerance (given, or automatic from the median
 * edge length), refused when it would erase features rather than hairs; and splitting
 * boundary edges at the boundary vertices that lie on them (T-junctions).
 * Based on: grid-bucketed fixed-radius neighbour search (Bentley, Stanat & Williams 1977);
 * T-junction resolution by edge splitting as in Barequet & Sharir, "Filling gaps in the
 * boundary of a polyhedron" (1995) and Borodin et al., "Progressive gap closing" (2002). */
#include "internal.h"
#include <math.h>

typedef svam__rmesh work;

/* ---- the tolerance ------------------------------------------------------------------ */

svam_status svam__repair_tolerance(svam_ctx *ctx, const svam__rmesh *w,
                                   const svam_repair_options *opt, double *tol)
{
    uint64_t *key;
    uint32_t *val;
    size_t t, n = 0;
    int k;
    svam_status st;
    *tol = opt->weld_tolerance;
    if (*tol > 0)
        return SVAM_OK;
    key = (uint64_t *)svam__malloc_array(ctx, 3 * w->nt + 1, sizeof *key);
    val = (uint32_t *)svam__malloc_array(ctx, 3 * w->nt + 1, sizeof *val);
    if (!key || !val) {
        svam__free(ctx, key);
        svam__free(ctx, val);
        return svam__nomem(ctx, "weld tolerance");
    }
    for (t = 0; t < w->nt; t++)
        for (k = 0; k < 3; k++) {
            const double *a = w->V + 3 * (size_t)w->T[3 * t + k];
            const double *b = w->V + 3 * (size_t)w->T[3 * t + (k + 1) % 3];
            double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
            double len = sqrt(dx * dx + dy * dy + dz * dz);
            if (len > 0 && isfinite(len)) {
                key[n] = svam__double_key(len);
                val[n++] = 0;
            }
        }
    st = svam__radix_sort_u64(ctx, key, val, n);
    *tol = 0.0;
    if (st == SVAM_OK && n > 0) {
        /* undo the order-preserving map: positive doubles map to bits | 2^63 */
        uint64_t bits = key[n / 2] ^ ((uint64_t)1 << 63);
        double median;
        memcpy(&median, &bits, sizeof median);
        *tol = opt->weld_fraction * median;
    }
    svam__free(ctx, key);
    svam__free(ctx, val);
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

static svam_status build_cells(svam_ctx *ctx, const double *V, size_t nv, double tol,
                               cell_index *ci)
{
    uint64_t *keys;
    size_t i;
    int axis;
    svam_status st = SVAM_OK;
    ci->cell = (int64_t *)svam__malloc_array(ctx, nv, 3 * sizeof *ci->cell);
    ci->order = (uint32_t *)svam__malloc_array(ctx, nv, sizeof *ci->order);
    keys = (uint64_t *)svam__malloc_array(ctx, nv, sizeof *keys);
    if (!ci->cell || !ci->order || !keys) {
        svam__free(ctx, keys);
        return svam__nomem(ctx, "near weld");
    }
    for (i = 0; i < 3 * nv; i++) {
        double c = floor(V[i] / (2.0 * tol));
        if (!(fabs(c) < 4.0e18))
            st = svam__fail(ctx, SVAM_E_INVALID_ARG, "weld tolerance %g is too small for "
                            "coordinate %g of vertex %zu", tol, V[i], i / 3);
        else
            ci->cell[i] = (int64_t)c;
    }
    for (i = 0; i < nv; i++)
        ci->order[i] = (uint32_t)i;
    for (axis = 2; axis >= 0 && st == SVAM_OK; axis--) {
        for (i = 0; i < nv; i++)
            keys[i] = (uint64_t)ci->cell[3 * (size_t)ci->order[i] + (size_t)axis] ^
                      ((uint64_t)1 << 63);
        st = svam__radix_sort_u64(ctx, keys, ci->order, nv);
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
static void link_near(const double *V, size_t n, const cell_index *ci, double tol, svam__uf *uf)
{
    size_t i;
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
                    if (u > v && dist2(V + 3 * (size_t)u, V + 3 * (size_t)v) <= tol * tol)
                        svam__uf_union(uf, u, v);
                }
            }
    }
}

static double tri_area(const work *w, const uint32_t *f)
{
    double n[3];
    svam__tri_cross(w->V + 3 * (size_t)f[0], w->V + 3 * (size_t)f[1], w->V + 3 * (size_t)f[2], n);
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

/* Would merging by target (#nv) erase more than hairs? The triangles of distinct
 * (exactly welded) corners it collapses may hold at most 1% of the surface's area
 * (needles and slivers hold next to none), and no vertex may move farther than 2·tol
 * (chains of near pairs). Fails with the figures otherwise. */
static svam_status weld_acceptable(svam_ctx *ctx, const work *w, const uint32_t *exact,
                                   const uint32_t *target, double tol)
{
    size_t t, i, collapsed = 0, far = 0;
    double area = 0, lost = 0;
    uint32_t first_t = SVAM_NONE, first_v = SVAM_NONE;
    for (t = 0; t < w->nt; t++) {
        const uint32_t *f = w->T + 3 * t;
        double a;
        if (exact[f[0]] == exact[f[1]] || exact[f[1]] == exact[f[2]] || exact[f[2]] == exact[f[0]])
            continue;
        a = tri_area(w, f);
        area += a;
        if (target[f[0]] == target[f[1]] || target[f[1]] == target[f[2]] ||
            target[f[2]] == target[f[0]]) {
            if (first_t == SVAM_NONE)
                first_t = (uint32_t)t;
            collapsed++;
            lost += a;
        }
    }
    for (i = 0; i < w->nv; i++)
        if (dist2(w->V + 3 * i, w->V + 3 * (size_t)target[i]) > 4.0 * tol * tol) {
            if (first_v == SVAM_NONE)
                first_v = (uint32_t)i;
            far++;
        }
    if (far > 0)
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "weld tolerance %g would chain %zu vertices into vertices more than "
                          "twice as far (first: vertex %lu into %lu): it is larger than the "
                          "mesh's features; use a smaller tolerance or weld=auto", tol, far,
                          (unsigned long)first_v, (unsigned long)target[first_v]);
    if (lost > 0.01 * area)
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "weld tolerance %g would collapse %zu of %zu triangles holding %.3g%% "
                          "of the surface's area (first: triangle %lu): it is larger than the "
                          "mesh's features; use a smaller tolerance or weld=auto", tol,
                          collapsed, w->nt, 100.0 * lost / area, (unsigned long)first_t);
    return SVAM_OK;
}

/* Near weld: exact duplicates are grouped first (linear time), then the distinct
 * positions are clustered; a cluster keeps its smallest input index. */
svam_status svam__repair_weld_near(svam_ctx *ctx, svam__rmesh *w, double tol,
                                   svam_repair_report *rep)
{
    cell_index ci = {NULL, NULL};
    svam__uf uf = {NULL, 0};
    double *U = NULL;
    uint32_t *vid = NULL, *rep_of = NULL, *target = NULL;
    size_t i, nkeep = 0, nu = 0;
    svam_status st;
    if (!(tol > 0) || !isfinite(tol))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "weld tolerance must be positive and "
                          "finite (got %g)", tol);
    st = svam__weld_exact(ctx, w->V, w->nv, &vid, &rep_of, &nu);
    if (st == SVAM_OK) {
        U = (double *)svam__malloc_array(ctx, nu, 3 * sizeof *U);
        target = (uint32_t *)svam__malloc_array(ctx, w->nv, sizeof *target);
        if (!U || !target)
            st = svam__nomem(ctx, "near weld");
        for (i = 0; st == SVAM_OK && i < nu; i++)
            memcpy(U + 3 * i, w->V + 3 * (size_t)rep_of[i], 3 * sizeof *U);
    }
    if (st == SVAM_OK)
        st = build_cells(ctx, U, nu, tol, &ci);
    if (st == SVAM_OK)
        st = svam__uf_init(ctx, &uf, nu);
    if (st == SVAM_OK) {
        link_near(U, nu, &ci, tol, &uf);
        /* welded ids follow first occurrence, so the smallest root is the smallest index */
        for (i = 0; i < w->nv; i++) {
            target[i] = rep_of[svam__uf_find(&uf, vid[i])];
            nkeep += target[i] == i;
        }
        st = weld_acceptable(ctx, w, vid, target, tol);
    }
    if (st == SVAM_OK) {
        size_t removed = w->nv - nkeep;
        st = svam__rmesh_renumber(ctx, w, target, nkeep);
        if (st == SVAM_OK)
            rep->vertices_welded_near = removed;
    }
    svam__uf_free(ctx, &uf);
    svam__free(ctx, ci.cell);
    svam__free(ctx, ci.order);
    svam__free(ctx, U);
    svam__free(ctx, vid);
    svam__free(ctx, rep_of);
    svam__free(ctx, target);
    return st;
}

/* ---- T-junctions -------------------------------------------------------------------- */

/* A split: boundary half-edge h (3t+k) at parameter s in (0,1) by vertex v. */
typedef struct tsplit {
    uint32_t h, v;
    double s;
} tsplit;

typedef struct tj_state {
    svam_ctx *ctx;
    const work *w;
    const svam__topo *tp;
    const uint32_t *bhe; /* #nb boundary half-edges */
    double tol;
    uint32_t v;          /* the vertex being queried */
    svam__vec splits;    /* tsplit */
} tj_state;

static svam_status tj_hit(void *user, uint32_t i)
{
    tj_state *S = (tj_state *)user;
    uint32_t h = S->bhe[i], t = h / 3, k = h % 3;
    uint32_t a = S->w->T[3 * t + k], b = S->w->T[3 * t + (k + 1) % 3];
    const double *pa = S->w->V + 3 * (size_t)a, *pb = S->w->V + 3 * (size_t)b;
    const double *p = S->w->V + 3 * (size_t)S->v;
    double d[3], q[3], len2, s, foot[3];
    tsplit sp;
    int j;
    uint32_t c = S->w->T[3 * t + (k + 2) % 3], me = S->tp->vid[S->v];
    if (S->tp->vid[a] == me || S->tp->vid[b] == me || S->tp->vid[c] == me)
        return SVAM_OK;
    for (j = 0; j < 3; j++) {
        d[j] = pb[j] - pa[j];
        q[j] = p[j] - pa[j];
    }
    len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (!(len2 > 0))
        return SVAM_OK;
    s = (q[0] * d[0] + q[1] * d[1] + q[2] * d[2]) / len2;
    if (!(s > 0 && s < 1))
        return SVAM_OK;
    for (j = 0; j < 3; j++)
        foot[j] = pa[j] + s * d[j];
    /* on the edge within tol, and not a vertex that merely sits near an end (a weld's) */
    if (dist2(p, foot) > S->tol * S->tol || dist2(p, pa) <= S->tol * S->tol ||
        dist2(p, pb) <= S->tol * S->tol)
        return SVAM_OK;
    sp.h = h;
    sp.v = S->v;
    sp.s = s;
    return svam__vec_push(S->ctx, &S->splits, &sp, 1) ? svam__nomem(S->ctx, "T-junctions")
                                                       : SVAM_OK;
}

static int split_cmp(const tsplit *a, const tsplit *b)
{
    if (a->h != b->h)
        return a->h < b->h ? -1 : 1;
    if (a->s != b->s)
        return a->s < b->s ? -1 : 1;
    return a->v < b->v ? -1 : a->v > b->v;
}

/* insertion sort runs are short; a merge sort keeps it O(n log n) when they are not */
static void sort_splits(tsplit *x, tsplit *tmp, size_t n)
{
    size_t mid = n / 2, i = 0, j, k = 0;
    if (n < 2)
        return;
    sort_splits(x, tmp, mid);
    sort_splits(x + mid, tmp, n - mid);
    j = mid;
    while (i < mid && j < n)
        tmp[k++] = split_cmp(&x[j], &x[i]) < 0 ? x[j++] : x[i++];
    while (i < mid)
        tmp[k++] = x[i++];
    while (j < n)
        tmp[k++] = x[j++];
    memcpy(x, tmp, n * sizeof *x);
}

/* Apply the sorted splits: each triangle has at most the splits of its first split edge
 * applied in this pass (the rest wait for the next); triangle (a, b, c) with points
 * p1..pm on a -> b becomes the fan (a, p1, c), (p1, p2, c), ..., (pm, b, c). */
static svam_status apply_splits(svam_ctx *ctx, work *w, const tsplit *sp, size_t n,
                                size_t *done)
{
    size_t i;
    uint32_t last_t = SVAM_NONE;
    /* room first: every split adds at most one triangle */
    svam_status st = svam__rmesh_reserve(ctx, w, w->nv, w->nt + n);
    if (st)
        return st;
    for (i = 0; i < n;) {
        uint32_t h = sp[i].h, t = h / 3, k = h % 3, a, b, c, prev;
        size_t j = i;
        while (j < n && sp[j].h == h)
            j++;
        if (t == last_t) { /* another edge of a triangle already split in this pass */
            i = j;
            continue;
        }
        last_t = t;
        a = w->T[3 * t + k];
        b = w->T[3 * t + (k + 1) % 3];
        c = w->T[3 * t + (k + 2) % 3];
        prev = a;
        for (; i < j; i++) {
            uint32_t *f = w->T + 3 * w->nt;
            if (sp[i].v == prev)
                continue;
            f[0] = prev;
            f[1] = sp[i].v;
            f[2] = c;
            w->nt++;
            prev = sp[i].v;
            (*done)++;
        }
        w->T[3 * t] = prev;
        w->T[3 * t + 1] = b;
        w->T[3 * t + 2] = c;
    }
    return SVAM_OK;
}

/* One pass: find the boundary vertices lying within tol of a boundary edge's interior. */
static svam_status tj_pass(svam_ctx *ctx, work *w, double tol, size_t *done, int *changed)
{
    svam_mesh m = svam__rmesh_view(w);
    svam__topo tp;
    svam__bvh bvh;
    tj_state S;
    uint32_t *bhe = NULL;
    double *box = NULL;
    unsigned char *onb = NULL;
    tsplit *tmp = NULL;
    size_t e, nb = 0, i;
    svam_status st = svam__topo_build(ctx, &m, &tp);
    *changed = 0;
    memset(&bvh, 0, sizeof bvh);
    svam__vec_init(&S.splits, sizeof(tsplit));
    if (st)
        return st;
    bhe = (uint32_t *)svam__malloc_array(ctx, tp.ne + 1, sizeof *bhe);
    box = (double *)svam__malloc_array(ctx, tp.ne + 1, 6 * sizeof *box);
    onb = (unsigned char *)svam__calloc(ctx, w->nv + 1, 1);
    if (!bhe || !box || !onb) {
        st = svam__nomem(ctx, "T-junctions");
        goto done;
    }
    for (e = 0; e < tp.ne; e++) {
        uint32_t h, t, k, a, b;
        int j;
        if (tp.edge[e + 1] - tp.edge[e] != 1)
            continue;
        h = tp.he[tp.edge[e]];
        t = h / 3;
        k = h % 3;
        a = w->T[3 * t + k];
        b = w->T[3 * t + (k + 1) % 3];
        onb[tp.rep[tp.vid[a]]] = onb[tp.rep[tp.vid[b]]] = 1;
        for (j = 0; j < 3; j++) {
            double lo = w->V[3 * (size_t)a + j], hi = w->V[3 * (size_t)b + j];
            if (lo > hi) {
                double x = lo;
                lo = hi;
                hi = x;
            }
            box[6 * nb + j] = lo - tol;
            box[6 * nb + 3 + j] = hi + tol;
        }
        bhe[nb++] = h;
    }
    if (nb == 0)
        goto done;
    st = svam__bvh_build(ctx, box, nb, &bvh);
    S.ctx = ctx;
    S.w = w;
    S.tp = &tp;
    S.bhe = bhe;
    S.tol = tol;
    for (i = 0; st == SVAM_OK && i < w->nv; i++) {
        double q[6];
        int j;
        if (!onb[i])
            continue;
        for (j = 0; j < 3; j++)
            q[j] = q[j + 3] = w->V[3 * i + j];
        S.v = (uint32_t)i;
        st = svam__bvh_query(ctx, &bvh, q, tj_hit, &S);
    }
    if (st == SVAM_OK && S.splits.len > 0) {
        tmp = (tsplit *)svam__malloc_array(ctx, S.splits.len, sizeof *tmp);
        if (!tmp) {
            st = svam__nomem(ctx, "T-junctions");
            goto done;
        }
        sort_splits((tsplit *)S.splits.data, tmp, S.splits.len);
        st = apply_splits(ctx, w, (const tsplit *)S.splits.data, S.splits.len, done);
        *changed = st == SVAM_OK;
    }
done:
    svam__free(ctx, tmp);
    svam__vec_free(ctx, &S.splits);
    svam__bvh_free(ctx, &bvh);
    svam__free(ctx, bhe);
    svam__free(ctx, box);
    svam__free(ctx, onb);
    svam__topo_free(ctx, &tp);
    return st;
}

svam_status svam__repair_tjunctions(svam_ctx *ctx, svam__rmesh *w, double tol,
                                    svam_repair_report *rep)
{
    int pass, changed = 1;
    svam_status st = SVAM_OK;
    if (!(tol > 0))
        return SVAM_OK;
    /* a triangle takes the splits of one edge per pass: three passes cover a triangle with
       T-junctions on every edge; more only for splits on the new edges (none expected) */
    for (pass = 0; pass < 6 && changed && st == SVAM_OK; pass++)
        st = tj_pass(ctx, w, tol, &rep->tjunctions_split, &changed);
    return st;
}
