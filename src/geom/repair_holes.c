/* geom/repair_holes.c — closing small holes: the boundary loops are traced (split into
 * simple loops where a vertex repeats), each loop of at most N edges is triangulated by
 * dynamic programming over its vertices, and every new triangle is checked exactly
 * (not degenerate, crossing no triangle of the mesh nor of the fills) before it is kept.
 * Based on: Barequet & Sharir, "Filling gaps in the boundary of a polyhedron" (1995)
 * (the O(n^3) optimal triangulation of a 3D polygon); Liepa, "Filling holes in meshes"
 * (2003) (the weight: largest dihedral angle first, then area). */
#include "internal.h"
#include <math.h>

typedef svam__rmesh work;

/* an edge of a hole, running the way the fill's triangles must use it */
typedef struct hedge {
    uint32_t from, to; /* welded ids */
    uint32_t tri;      /* the mesh triangle on the other side */
} hedge;

typedef struct weight {
    double angle, area; /* largest dihedral angle (radians), total area */
} weight;

static const double *P(const work *w, uint32_t i) { return w->V + 3 * (size_t)i; }

static void tri_normal(const double *a, const double *b, const double *c, double n[3])
{
    double l;
    int k;
    svam__tri_cross(a, b, c, n);
    l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (k = 0; k < 3 && l > 0; k++)
        n[k] /= l;
}

static double angle_between(const double *n, const double *m)
{
    double d = n[0] * m[0] + n[1] * m[1] + n[2] * m[2];
    return acos(d > 1 ? 1 : d < -1 ? -1 : d);
}

/* a < b: angles within 1e-6 rad count as equal (flat holes: noise) and area decides */
static int weight_less(const weight *a, const weight *b, int area_only)
{
    if (!area_only && fabs(a->angle - b->angle) > 1e-6)
        return a->angle < b->angle;
    return a->area < b->area;
}

typedef struct dp {
    size_t n;
    const double **p;      /* #n loop points */
    const double *nbr;     /* #n×3 unit normals of the mesh triangles on edges i -> i+1 */
    weight *W;             /* #n×n, W[i*n+k] for i < k */
    uint32_t *lam;         /* #n×n chosen apex, SVAM_NONE when no valid triangulation */
    int area_only;
} dp;

/* unit normal of the triangle on the i side of chord (i, k) (i < k): the mesh's
 * neighbour for k == i+1, else the apex chosen for the sub-polygon */
static int side_normal(const dp *D, size_t i, size_t k, double n[3])
{
    uint32_t m;
    if (k == i + 1) {
        memcpy(n, D->nbr + 3 * i, 3 * sizeof *n);
        return 1;
    }
    m = D->lam[i * D->n + k];
    if (m == SVAM_NONE)
        return 0;
    tri_normal(D->p[i], D->p[m], D->p[k], n);
    return 1;
}

static void dp_solve(dp *D)
{
    size_t n = D->n, len, i, k, m;
    for (i = 0; i + 1 < n; i++) {
        D->W[i * n + i + 1].angle = D->W[i * n + i + 1].area = 0;
        D->lam[i * n + i + 1] = (uint32_t)i; /* marks "solved": an edge */
    }
    for (len = 2; len < n; len++)
        for (i = 0; i + len < n; i++) {
            weight best;
            uint32_t arg = SVAM_NONE;
            k = i + len;
            best.angle = best.area = HUGE_VAL;
            for (m = i + 1; m < k; m++) {
                weight c;
                double nt[3], ns[3], cr[3];
                if ((m > i + 1 && D->lam[i * n + m] == SVAM_NONE) ||
                    (k > m + 1 && D->lam[m * n + k] == SVAM_NONE))
                    continue;
                if (svam__collinear3(D->p[i], D->p[m], D->p[k]))
                    continue;
                tri_normal(D->p[i], D->p[m], D->p[k], nt);
                c.angle = D->W[i * n + m].angle > D->W[m * n + k].angle ? D->W[i * n + m].angle
                                                                        : D->W[m * n + k].angle;
                if (side_normal(D, i, m, ns) && angle_between(nt, ns) > c.angle)
                    c.angle = angle_between(nt, ns);
                if (side_normal(D, m, k, ns) && angle_between(nt, ns) > c.angle)
                    c.angle = angle_between(nt, ns);
                if (len == n - 1 && angle_between(nt, D->nbr + 3 * (n - 1)) > c.angle)
                    c.angle = angle_between(nt, D->nbr + 3 * (n - 1)); /* closing edge */
                svam__tri_cross(D->p[i], D->p[m], D->p[k], cr);
                c.area = D->W[i * n + m].area + D->W[m * n + k].area +
                         0.5 * sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
                if (arg == SVAM_NONE || weight_less(&c, &best, D->area_only)) {
                    best = c;
                    arg = (uint32_t)m;
                }
            }
            D->W[i * n + k] = best;
            D->lam[i * n + k] = arg;
        }
}

/* triangles of the solution for chord (i, k) appended to out (loop-local indices) */
static void dp_collect(const dp *D, size_t i, size_t k, uint32_t *out, size_t *nout)
{
    uint32_t m;
    if (k <= i + 1)
        return;
    m = D->lam[i * D->n + k];
    out[3 * *nout] = (uint32_t)i;
    out[3 * *nout + 1] = m;
    out[3 * *nout + 2] = (uint32_t)k;
    (*nout)++;
    dp_collect(D, i, m, out, nout);
    dp_collect(D, m, k, out, nout);
}

/* ---- ear clipping in the loop's plane ------------------------------------------------ */

/* Triangles (loop-local indices) of an ear-clipping triangulation of the loop projected
 * along the dominant axis of its Newell normal (dropping a coordinate is exact, so every
 * orient2d below is exact): an ear is a corner turning the loop's way with no other loop
 * vertex in or on its triangle. The answer for flat holes with concave outlines (a
 * crescent between two arcs), where the 3D optimum may fold. 0 when no ear is found. */
static int ear_clip(const double *const *p, size_t n, uint32_t *idx, uint32_t *out,
                    size_t *nout)
{
    double nrm[3] = {0, 0, 0};
    size_t i, m = n;
    int ax, u, v, turn;
    for (i = 0; i < n; i++) {
        const double *a = p[i], *b = p[(i + 1) % n];
        nrm[0] += (a[1] - b[1]) * (a[2] + b[2]);
        nrm[1] += (a[2] - b[2]) * (a[0] + b[0]);
        nrm[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    ax = fabs(nrm[1]) > fabs(nrm[0]) ? 1 : 0;
    ax = fabs(nrm[2]) > fabs(nrm[ax]) ? 2 : ax;
    u = (ax + 1) % 3;
    v = (ax + 2) % 3;
    turn = nrm[ax] > 0 ? 1 : -1; /* (u, v, ax) is right-handed */
    for (i = 0; i < n; i++)
        idx[i] = (uint32_t)i;
    *nout = 0;
    while (m > 3) {
        size_t k, found = m;
        for (k = 0; k < m && found == m; k++) {
            uint32_t a = idx[(k + m - 1) % m], b = idx[k], c = idx[(k + 1) % m];
            double pa[2], pb[2], pc[2];
            size_t j;
            int ok;
            pa[0] = p[a][u], pa[1] = p[a][v];
            pb[0] = p[b][u], pb[1] = p[b][v];
            pc[0] = p[c][u], pc[1] = p[c][v];
            ok = svam_orient2d_sign(pa, pb, pc) == turn;
            for (j = 0; j < m && ok; j++) {
                uint32_t q = idx[j];
                double pq[2];
                if (q == a || q == b || q == c)
                    continue;
                pq[0] = p[q][u], pq[1] = p[q][v];
                ok = !(svam_orient2d_sign(pa, pb, pq) != -turn &&
                       svam_orient2d_sign(pb, pc, pq) != -turn &&
                       svam_orient2d_sign(pc, pa, pq) != -turn);
            }
            if (ok)
                found = k;
        }
        if (found == m)
            return 0;
        out[3 * *nout] = idx[(found + m - 1) % m];
        out[3 * *nout + 1] = idx[found];
        out[3 * *nout + 2] = idx[(found + 1) % m];
        (*nout)++;
        memmove(idx + found, idx + found + 1, (m - found - 1) * sizeof *idx);
        m--;
    }
    out[3 * *nout] = idx[0];
    out[3 * *nout + 1] = idx[1];
    out[3 * *nout + 2] = idx[2];
    (*nout)++;
    return 1;
}

static double fill_area(const double *const *p, const uint32_t *tri, size_t n)
{
    double a = 0, c[3];
    size_t i;
    for (i = 0; i < n; i++) {
        svam__tri_cross(p[tri[3 * i]], p[tri[3 * i + 1]], p[tri[3 * i + 2]], c);
        a += 0.5 * sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
    }
    return a;
}

/* ---- the exact check ---------------------------------------------------------------- */

typedef struct fill_check {
    const work *w;
    const svam__topo *tp;
    const double *q[3];   /* the triangle tested */
    uint64_t qid[3];
    int bad;
} fill_check;

static svam_status check_hit(void *user, uint32_t t)
{
    fill_check *C = (fill_check *)user;
    const uint32_t *f = C->w->T + 3 * (size_t)t;
    const double *a[3];
    uint64_t ia[3];
    int k;
    if (C->tp->cdeg[t])
        return SVAM_OK;
    for (k = 0; k < 3; k++) {
        a[k] = P(C->w, f[k]);
        ia[k] = C->tp->vid[f[k]];
    }
    if (svam_tri_tri_improper(a, ia, C->q, C->qid)) {
        C->bad = 1;
        return SVAM_E_GEOMETRY; /* stops the query; not an error of the call */
    }
    return SVAM_OK;
}

/* Do the candidate triangles (welded ids, #nc×3) cross the mesh (when bvh is not NULL),
 * each other, or the earlier fills (added, welded ids #na×3)? */
static svam_status fill_crosses(svam_ctx *ctx, const work *w, const svam__topo *tp,
                                const svam__bvh *bvh, const uint32_t *cand, size_t nc,
                                const svam__vec *added, int *bad)
{
    fill_check C;
    size_t i, j;
    const uint32_t *A = (const uint32_t *)added->data;
    svam_status st = SVAM_OK;
    C.w = w;
    C.tp = tp;
    *bad = 0;
    for (i = 0; i < nc && !*bad; i++) {
        double box[6];
        int k, l;
        for (k = 0; k < 3; k++) {
            C.q[k] = P(w, tp->rep[cand[3 * i + k]]);
            C.qid[k] = cand[3 * i + k];
        }
        for (l = 0; l < 3; l++) {
            box[l] = box[l + 3] = C.q[0][l];
            for (k = 1; k < 3; k++) {
                box[l] = C.q[k][l] < box[l] ? C.q[k][l] : box[l];
                box[l + 3] = C.q[k][l] > box[l + 3] ? C.q[k][l] : box[l + 3];
            }
        }
        C.bad = 0;
        st = bvh ? svam__bvh_query(ctx, bvh, box, check_hit, &C) : SVAM_OK;
        if (C.bad) {
            *bad = 1;
            return SVAM_OK;
        }
        if (st)
            return st;
        for (j = 0; j < nc + added->len && !*bad; j++) {
            const uint32_t *g = j < nc ? cand + 3 * j : A + 3 * (j - nc);
            const double *b[3];
            uint64_t ib[3];
            if (j == i)
                continue;
            for (k = 0; k < 3; k++) {
                b[k] = P(w, tp->rep[g[k]]);
                ib[k] = g[k];
            }
            *bad = svam_tri_tri_improper(C.q, C.qid, b, ib);
        }
    }
    return SVAM_OK;
}

/* ---- loops -------------------------------------------------------------------------- */

typedef struct holes_state {
    svam_ctx *ctx;
    work *w;
    svam__topo tp;
    svam__bvh bvh;
    hedge *he;           /* #nh hole edges sorted by from */
    size_t nh;
    uint32_t *out_off;   /* #nu+1 CSR of he by from */
    unsigned char *used; /* #nh */
    uint32_t *vpos;      /* #nu position of a vertex on the current path, SVAM_NONE */
    svam__vec added;     /* uint32 ×3 per element: the fills so far, welded ids */
    size_t max_edges;
    int union_follows;   /* a fill may cross the mesh: the self-union resolves it */
    svam_repair_report *rep;
} holes_state;

static void record_hole(holes_state *H, size_t edges, double area, uint32_t v, int filled)
{
    svam_repair_report *r = H->rep;
    r->holes_found++;
    if (filled == 1) {
        r->holes_filled++;
        r->hole_area_added += area;
    } else {
        r->holes_too_large += filled == 0;
        if (edges > r->largest_hole_left)
            r->largest_hole_left = edges;
    }
    if (r->nholes_listed < SVAM_REPAIR_MAX_HOLES) {
        svam_repair_hole *h = &r->hole[r->nholes_listed++];
        h->edges = edges;
        h->area = filled == 1 ? area : 0;
        h->first_vertex = v;
        h->filled = filled;
    }
}

/* Triangulate the loop of hole edges E (#n, E[i].to == E[i+1].from) and keep the fill if
 * it passes the exact check. */
static svam_status fill_loop(holes_state *H, const hedge *const *E, size_t n)
{
    svam_ctx *ctx = H->ctx;
    work *w = H->w;
    dp D;
    uint32_t *tri = NULL, *cand = NULL, *idx = NULL;
    size_t i, nout = 0;
    int attempt, bad = 1;
    double area = 0;
    svam_status st = SVAM_OK;
    if (n > H->max_edges || n < 3) {
        record_hole(H, n, 0, H->tp.rep[E[0]->from], 0);
        return SVAM_OK;
    }
    memset(&D, 0, sizeof D);
    D.n = n;
    D.p = (const double **)svam__malloc_array(ctx, n, sizeof *D.p);
    D.nbr = (double *)svam__malloc_array(ctx, n, 3 * sizeof(double));
    D.W = (weight *)svam__malloc_array(ctx, n * n, sizeof *D.W);
    D.lam = (uint32_t *)svam__malloc_array(ctx, n * n, sizeof *D.lam);
    tri = (uint32_t *)svam__malloc_array(ctx, n, 3 * sizeof *tri);
    cand = (uint32_t *)svam__malloc_array(ctx, n, 3 * sizeof *cand);
    idx = (uint32_t *)svam__malloc_array(ctx, n, sizeof *idx);
    if (!D.p || !D.nbr || !D.W || !D.lam || !tri || !cand || !idx) {
        st = svam__nomem(ctx, "hole filling");
        goto done;
    }
    for (i = 0; i < n; i++) {
        const uint32_t *f = w->T + 3 * (size_t)E[i]->tri;
        D.p[i] = P(w, H->tp.rep[E[i]->from]);
        /* the neighbour runs the edge the other way: its normal is the fill's reference */
        tri_normal(P(w, f[0]), P(w, f[1]), P(w, f[2]), (double *)D.nbr + 3 * i);
    }
    /* Liepa's weight, then ear clipping in the loop's plane, then the smallest area */
    for (attempt = 0; attempt < 3 && bad && st == SVAM_OK; attempt++) {
        nout = 0;
        if (attempt == 1) {
            if (!ear_clip(D.p, n, idx, tri, &nout))
                continue;
            area = fill_area(D.p, tri, nout);
        } else {
            D.area_only = attempt == 2;
            dp_solve(&D);
            if (D.lam[n - 1] == SVAM_NONE)
                continue; /* every triangulation has a zero-area triangle */
            dp_collect(&D, 0, n - 1, tri, &nout);
            area = D.W[n - 1].area;
        }
        for (i = 0; i < 3 * nout; i++)
            cand[i] = E[tri[i]]->from;
        for (i = 0; i < nout && nout; i++) /* ear clipping can make a flat triangle */
            if (svam__collinear3(D.p[tri[3 * i]], D.p[tri[3 * i + 1]], D.p[tri[3 * i + 2]]))
                nout = 0;
        if (nout == 0)
            continue;
        st = fill_crosses(ctx, w, &H->tp, &H->bvh, cand, nout, &H->added, &bad);
        if (st == SVAM_OK && bad && H->union_follows) {
            /* crossing the rest of the mesh is what the self-union resolves */
            st = fill_crosses(ctx, w, &H->tp, NULL, cand, nout, &H->added, &bad);
            H->rep->holes_crossing += st == SVAM_OK && !bad;
        }
    }
    if (st == SVAM_OK && !bad) {
        st = svam__vec_push(ctx, &H->added, cand, nout) ? svam__nomem(ctx, "hole filling")
                                                         : SVAM_OK;
        if (st == SVAM_OK) {
            H->rep->hole_triangles_added += nout;
            record_hole(H, n, area, H->tp.rep[E[0]->from], 1);
        }
    } else if (st == SVAM_OK) {
        record_hole(H, n, 0, H->tp.rep[E[0]->from], -1);
    }
done:
    svam__free(ctx, (void *)D.p);
    svam__free(ctx, (void *)D.nbr);
    svam__free(ctx, D.W);
    svam__free(ctx, D.lam);
    svam__free(ctx, tri);
    svam__free(ctx, cand);
    svam__free(ctx, idx);
    return st;
}

/* Walk the unused hole edges from e0; each time the walk meets a vertex already on its
 * path, the part since then is a simple loop: filled (or recorded) and cut off. A walk
 * that cannot go on (an edge with no successor: a misoriented boundary) is dropped. */
static svam_status trace_from(holes_state *H, size_t e0, const hedge **path)
{
    size_t len = 0;
    uint32_t x;
    svam_status st = SVAM_OK;
    path[len++] = &H->he[e0];
    H->used[e0] = 1;
    H->vpos[H->he[e0].from] = 0;
    x = H->he[e0].to;
    while (st == SVAM_OK && len > 0) {
        uint32_t j;
        if (H->vpos[x] != SVAM_NONE) {
            size_t start = H->vpos[x], i;
            st = fill_loop(H, path + start, len - start);
            for (i = start; i < len; i++)
                H->vpos[path[i]->from] = SVAM_NONE;
            len = start;
            if (len == 0)
                break;
        }
        H->vpos[x] = (uint32_t)len;
        for (j = H->out_off[x]; j < H->out_off[x + 1] && H->used[j]; j++)
            ;
        if (j == H->out_off[x + 1]) { /* dead end */
            size_t i;
            for (i = 0; i < len; i++)
                H->vpos[path[i]->from] = SVAM_NONE;
            H->vpos[x] = SVAM_NONE;
            break;
        }
        H->used[j] = 1;
        path[len++] = &H->he[j];
        x = H->he[j].to;
    }
    return st;
}

static svam_status collect_hole_edges(holes_state *H)
{
    const svam__topo *tp = &H->tp;
    size_t e, i, n = 0;
    hedge *tmp;
    for (e = 0; e < tp->ne; e++)
        n += tp->edge[e + 1] - tp->edge[e] == 1;
    H->he = (hedge *)svam__malloc_array(H->ctx, n + 1, sizeof *H->he);
    tmp = (hedge *)svam__malloc_array(H->ctx, n + 1, sizeof *tmp);
    H->out_off = (uint32_t *)svam__calloc(H->ctx, tp->nu + 1, sizeof *H->out_off);
    H->used = (unsigned char *)svam__calloc(H->ctx, n + 1, 1);
    H->vpos = (uint32_t *)svam__malloc_array(H->ctx, tp->nu + 1, sizeof *H->vpos);
    if (!H->he || !tmp || !H->out_off || !H->used || !H->vpos) {
        svam__free(H->ctx, tmp);
        return svam__nomem(H->ctx, "hole filling");
    }
    n = 0;
    for (e = 0; e < tp->ne; e++) {
        uint32_t h;
        if (tp->edge[e + 1] - tp->edge[e] != 1)
            continue;
        h = tp->he[tp->edge[e]];
        tmp[n].from = SVAM__HE_TO(tp, h); /* the fill runs the edge backwards */
        tmp[n].to = SVAM__HE_FROM(tp, h);
        tmp[n].tri = h / 3;
        H->out_off[tmp[n].from + 1]++;
        n++;
    }
    for (i = 0; i < tp->nu; i++) {
        H->out_off[i + 1] += H->out_off[i];
        H->vpos[i] = SVAM_NONE;
    }
    for (i = 0; i < n; i++) /* counting sort by from, stable */
        H->he[H->out_off[tmp[i].from]++] = tmp[i];
    for (i = tp->nu; i > 0; i--)
        H->out_off[i] = H->out_off[i - 1];
    H->out_off[0] = 0;
    H->nh = n;
    svam__free(H->ctx, tmp);
    return SVAM_OK;
}

static svam_status tri_boxes_bvh(holes_state *H)
{
    svam_mesh m = svam__rmesh_view(H->w);
    double *box = (double *)svam__malloc_array(H->ctx, H->w->nt + 1, 6 * sizeof *box);
    size_t t;
    svam_status st;
    if (!box)
        return svam__nomem(H->ctx, "hole filling");
    for (t = 0; t < H->w->nt; t++)
        svam__tri_box(&m, t, box + 6 * t);
    st = svam__bvh_build(H->ctx, box, H->w->nt, &H->bvh);
    svam__free(H->ctx, box);
    return st;
}

/* the fills, appended as triangles of the mesh (input vertex indices) */
static svam_status append_fills(holes_state *H)
{
    const uint32_t *A = (const uint32_t *)H->added.data;
    size_t i, n = H->added.len;
    svam_status st = svam__rmesh_reserve(H->ctx, H->w, H->w->nv, H->w->nt + n);
    if (st)
        return st;
    for (i = 0; i < 3 * n; i++)
        H->w->T[3 * H->w->nt + i] = H->tp.rep[A[i]];
    H->w->nt += n;
    return SVAM_OK;
}

svam_status svam__repair_holes(svam_ctx *ctx, svam__rmesh *w, size_t max_edges,
                               int union_follows, svam_repair_report *rep)
{
    holes_state H;
    svam_mesh m = svam__rmesh_view(w);
    const hedge **path = NULL;
    size_t e;
    svam_status st;
    memset(&H, 0, sizeof H);
    H.ctx = ctx;
    H.w = w;
    H.max_edges = max_edges;
    H.union_follows = union_follows;
    H.rep = rep;
    svam__vec_init(&H.added, 3 * sizeof(uint32_t));
    st = svam__topo_build(ctx, &m, &H.tp);
    if (st)
        return st;
    st = collect_hole_edges(&H);
    if (st == SVAM_OK && H.nh > 0) {
        path = (const hedge **)svam__malloc_array(ctx, H.nh, sizeof *path);
        st = path ? tri_boxes_bvh(&H) : svam__nomem(ctx, "hole filling");
    }
    for (e = 0; st == SVAM_OK && e < H.nh; e++)
        if (!H.used[e])
            st = trace_from(&H, e, path);
    if (st == SVAM_OK && H.added.len > 0)
        st = append_fills(&H);
    svam__free(ctx, (void *)path);
    svam__free(ctx, H.he);
    svam__free(ctx, H.out_off);
    svam__free(ctx, H.used);
    svam__free(ctx, H.vpos);
    svam__vec_free(ctx, &H.added);
    svam__bvh_free(ctx, &H.bvh);
    svam__topo_free(ctx, &H.tp);
    return st;
}
