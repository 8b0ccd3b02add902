/* geom/diagnose.c — mesh diagnosis: edges, fans, shells, degenerate and duplicate
 * triangles, exact self-intersections (BVH broad phase) and exact shell nesting parity.
 * Based on: Shewchuk's adaptive exact orientation predicates (1997) via svam/predicates.h;
 * Simulation of Simplicity (Edelsbrunner & Mücke 1990) for the perturbed ray of the
 * point-in-closed-surface parity test; the exact improper triangle-pair test of
 * svam/predicates.h for self-intersections. */
#include "internal.h"
#include <math.h>
#include <stdio.h>

/* ---- exact helpers ------------------------------------------------------------------ */

/* orient2d of the projection of a, b, c onto coordinates (u, v) */
static int orient2_proj(const double *a, const double *b, const double *c, int u, int v)
{
    double pa[2], pb[2], pc[2];
    pa[0] = a[u], pa[1] = a[v];
    pb[0] = b[u], pb[1] = b[v];
    pc[0] = c[u], pc[1] = c[v];
    return svam_orient2d_sign(pa, pb, pc);
}

/* sign of det[b-a, c-a, d-a] (> 0: d on the side the right-hand normal of abc points to) */
static int orient3(const double *a, const double *b, const double *c, const double *d)
{
    return svam_orient3d_sign(a, b, c, d);
}

int svam__collinear3(const double *a, const double *b, const double *c)
{
    return orient2_proj(a, b, c, 0, 1) == 0 && orient2_proj(a, b, c, 1, 2) == 0 &&
           orient2_proj(a, b, c, 2, 0) == 0;
}

/* ---- cheap exact certificates that a triangle pair is proper ------------------------
 * Disjoint projections onto a coordinate plane prove disjoint triangles/segments, and the
 * 2D orientations there are fast (their filters rarely fail: the projected configuration
 * is well-conditioned even when the 3D one is nearly coplanar, the slow case of orient3d,
 * e.g. a flat face triangulated as a fan). Anything not certified goes to the exact test. */

typedef struct proj {
    int u, v;
} proj;

static int o2(const double *a, const double *b, const double *c, proj p)
{
    return orient2_proj(a, b, c, p.u, p.v);
}

/* the coordinate plane across A's largest normal component (any plane is valid; this one
 * keeps A's projection fat) */
static proj pick_projection(const double *const A[3])
{
    double e1[3], e2[3], n[3];
    int k;
    proj p;
    for (k = 0; k < 3; k++) {
        e1[k] = A[1][k] - A[0][k];
        e2[k] = A[2][k] - A[0][k];
    }
    n[0] = fabs(e1[1] * e2[2] - e1[2] * e2[1]);
    n[1] = fabs(e1[2] * e2[0] - e1[0] * e2[2]);
    n[2] = fabs(e1[0] * e2[1] - e1[1] * e2[0]);
    if (n[0] >= n[1] && n[0] >= n[2])
        p.u = 1, p.v = 2;
    else if (n[1] >= n[2])
        p.u = 2, p.v = 0;
    else
        p.u = 0, p.v = 1;
    return p;
}

/* all of pts strictly on the other side of line (a, b) than c */
static int beyond_edge(const double *a, const double *b, const double *c,
                       const double *const *pts, int n, proj p)
{
    int s = o2(a, b, c, p), i;
    if (s == 0)
        return 0;
    for (i = 0; i < n; i++)
        if (o2(a, b, pts[i], p) * s >= 0)
            return 0;
    return 1;
}

/* projected closed segment qr and triangle T disjoint (separating axis: T's edges, the
 * segment's line) */
static int seg_tri_apart_2d(const double *q, const double *r, const double *const T[3], proj p)
{
    const double *seg[2];
    int i, s0, s1, s2;
    seg[0] = q, seg[1] = r;
    for (i = 0; i < 3; i++)
        if (beyond_edge(T[i], T[(i + 1) % 3], T[(i + 2) % 3], seg, 2, p))
            return 1;
    s0 = o2(q, r, T[0], p), s1 = o2(q, r, T[1], p), s2 = o2(q, r, T[2], p);
    return (s0 > 0 && s1 > 0 && s2 > 0) || (s0 < 0 && s1 < 0 && s2 < 0);
}

static int tri_tri_apart_2d(const double *const A[3], const double *const B[3], proj p)
{
    int i;
    for (i = 0; i < 3; i++)
        if (beyond_edge(A[i], A[(i + 1) % 3], A[(i + 2) % 3], B, 3, p) ||
            beyond_edge(B[i], B[(i + 1) % 3], B[(i + 2) % 3], A, 3, p))
            return 1;
    return 0;
}

static int seg_box_apart(const double *q, const double *r, const double *const T[3])
{
    int k;
    for (k = 0; k < 3; k++) {
        double lo = q[k] < r[k] ? q[k] : r[k], hi = q[k] < r[k] ? r[k] : q[k];
        double tlo = T[0][k], thi = T[0][k];
        int i;
        for (i = 1; i < 3; i++) {
            if (T[i][k] < tlo)
                tlo = T[i][k];
            if (T[i][k] > thi)
                thi = T[i][k];
        }
        if (hi < tlo || lo > thi)
            return 1;
    }
    return 0;
}

/* the opposite edge of one triangle misses the other, for both (vertex-sharing pairs) */
static int opposite_edges_miss(const double *const A[3], int ia, const double *const B[3],
                               int ib, proj p)
{
    const double *a1 = A[(ia + 1) % 3], *a2 = A[(ia + 2) % 3];
    const double *b1 = B[(ib + 1) % 3], *b2 = B[(ib + 2) % 3];
    return (seg_box_apart(a1, a2, B) || seg_tri_apart_2d(a1, a2, B, p)) &&
           (seg_box_apart(b1, b2, A) || seg_tri_apart_2d(b1, b2, A, p));
}

/* 1 if the pair is certainly proper; 0 if the exact test must decide */
static int certainly_proper(const double *const A[3], const uint64_t ia[3],
                            const double *const B[3], const uint64_t ib[3])
{
    int i, j, shared = 0, sa = -1, sb = -1, na = -1, nb = -1;
    proj p = pick_projection(A);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (ia[i] == ib[j]) {
                shared++;
                sa = i;
                sb = j;
            }
    if (shared == 0)
        return tri_tri_apart_2d(A, B, p);
    if (shared == 1)
        return opposite_edges_miss(A, sa, B, sb, p);
    if (shared == 2) {
        /* an edge: the third vertices strictly on opposite sides of it in a projection
         * where A is not flat cannot be coplanar on the same side */
        for (i = 0; i < 3; i++) {
            int in = 0;
            for (j = 0; j < 3; j++)
                in |= ia[i] == ib[j];
            if (!in)
                na = i;
        }
        for (j = 0; j < 3; j++) {
            int in = 0;
            for (i = 0; i < 3; i++)
                in |= ib[j] == ia[i];
            if (!in)
                nb = j;
        }
        return o2(A[(na + 1) % 3], A[(na + 2) % 3], A[na], p) *
                   o2(A[(na + 1) % 3], A[(na + 2) % 3], B[nb], p) < 0;
    }
    return 0;
}

/* Non-degenerate triangles a, b (input indices): do they meet anywhere except in the
 * vertices/edge they share (by welded id)? */
static int improper_pair(const svam_mesh *m, const svam__topo *tp, uint32_t a, uint32_t b)
{
    const double *A[3], *B[3];
    uint64_t ia[3], ib[3];
    int k;
    for (k = 0; k < 3; k++) {
        A[k] = m->V + 3 * (size_t)m->T[3 * (size_t)a + (size_t)k];
        B[k] = m->V + 3 * (size_t)m->T[3 * (size_t)b + (size_t)k];
        ia[k] = tp->tw[3 * (size_t)a + (size_t)k];
        ib[k] = tp->tw[3 * (size_t)b + (size_t)k];
    }
    if (certainly_proper(A, ia, B, ib))
        return 0;
    return svam_tri_tri_improper(A, ia, B, ib);
}

/* ---- exact nesting parity ------------------------------------------------------------
 * Ray from q = p + (δ, ε, ε²) along +x, with ε ≫ ε² ≫ δ > 0 infinitesimal: it never
 * meets an edge or vertex, so the number of triangles it crosses has the parity of
 * "q inside the closed surface". */

/* sign of orient2d((u,w), q) in the (y, z) projection at the perturbed q */
static int perturbed_side_yz(const double *u, const double *w, const double *p)
{
    int s = orient2_proj(u, w, p, 1, 2);
    if (s)
        return s;
    if (w[2] != u[2])
        return u[2] > w[2] ? 1 : -1; /* coefficient of ε: -(w_z - u_z) */
    return w[1] > u[1] ? 1 : -1;     /* coefficient of ε²: w_y - u_y */
}

static int ray_crosses(const double *a, const double *b, const double *c, const double *p)
{
    int nx = orient2_proj(a, b, c, 1, 2), d;
    if (nx == 0)
        return 0;
    if (perturbed_side_yz(a, b, p) != nx || perturbed_side_yz(b, c, p) != nx ||
        perturbed_side_yz(c, a, p) != nx)
        return 0;
    /* det[b-a, c-a, q-a] = D(p) + n_y ε + n_z ε² + n_x δ; the hit is beyond q iff its sign
     * is -sign(n_x) */
    d = orient3(a, b, c, p);
    if (!d)
        d = orient2_proj(a, b, c, 2, 0);
    if (!d)
        d = orient2_proj(a, b, c, 0, 1);
    if (!d)
        d = nx;
    return d == -nx;
}

svam_status svam__group_by_shell(svam_ctx *ctx, const svam__topo *tp, uint32_t **start_out,
                                 uint32_t **tri_out)
{
    size_t s, t, ns = tp->nshells;
    uint32_t *start = (uint32_t *)svam__calloc(ctx, ns + 1, sizeof *start);
    uint32_t *tri = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *tri);
    *start_out = *tri_out = NULL;
    if (!start || !tri) {
        svam__free(ctx, start);
        svam__free(ctx, tri);
        return svam__nomem(ctx, "shells");
    }
    /* counting sort: keeps triangle order inside each shell */
    for (t = 0; t < tp->nt; t++)
        if (tp->shell[t] != SVAM_NONE)
            start[tp->shell[t] + 1]++;
    for (s = 0; s < ns; s++)
        start[s + 1] += start[s];
    for (t = 0; t < tp->nt; t++)
        if (tp->shell[t] != SVAM_NONE)
            tri[start[tp->shell[t]]++] = (uint32_t)t;
    for (s = ns; s > 0; s--)
        start[s] = start[s - 1];
    start[0] = 0;
    *start_out = start;
    *tri_out = tri;
    return SVAM_OK;
}

typedef struct parity_query {
    const svam_mesh *m;
    const svam__topo *tp;
    const uint32_t *tri;  /* BVH box i is triangle tri[i] */
    const double *p;      /* probe */
    size_t self;          /* the probe's own shell */
    unsigned char parity;
} parity_query;

static svam_status parity_hit(void *user, uint32_t i)
{
    parity_query *q = (parity_query *)user;
    const uint32_t *f;
    if (q->tp->shell[q->tri[i]] == q->self)
        return SVAM_OK;
    f = q->m->T + 3 * (size_t)q->tri[i];
    q->parity ^= (unsigned char)ray_crosses(q->m->V + 3 * (size_t)f[0],
                                            q->m->V + 3 * (size_t)f[1],
                                            q->m->V + 3 * (size_t)f[2], q->p);
    return SVAM_OK;
}

/* The crossings of the ray from a shell's probe with each other closed shell add up
 * (mod 2) to that shell's parity, so the sum over all of them is the nesting parity:
 * one query of a tree over the triangles of closed shells with the ray's box (x from
 * the probe on, y and z the probe's) visits only triangles the ray can cross. A tree over
 * shell boxes instead tested every triangle of every shell whose box holds the probe:
 * quadratic for nested layer shells (the outermost wraps all the others). */
svam_status svam__shell_parity(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                               const unsigned char *closed, unsigned char *par)
{
    double *bb = NULL, xmax = -HUGE_VAL;
    uint32_t *tri = NULL, *probe = NULL;
    size_t s, t, n = 0, ns = tp->nshells;
    svam__bvh bvh;
    parity_query q;
    svam_status st = SVAM_OK;
    memset(par, 0, ns);
    if (ns < 2)
        return SVAM_OK;
    memset(&bvh, 0, sizeof bvh);
    tri = (uint32_t *)svam__malloc_array(ctx, tp->nt ? tp->nt : 1, sizeof *tri);
    bb = (double *)svam__malloc_array(ctx, tp->nt ? tp->nt : 1, 6 * sizeof *bb);
    probe = (uint32_t *)svam__malloc_array(ctx, ns, sizeof *probe);
    if (!tri || !bb || !probe)
        st = svam__nomem(ctx, "shell parity");
    for (s = 0; st == SVAM_OK && s < ns; s++)
        probe[s] = UINT32_MAX;
    for (t = 0; st == SVAM_OK && t < tp->nt; t++) {
        uint32_t sh = tp->shell[t];
        if (sh == SVAM_NONE)
            continue;
        if (probe[sh] == UINT32_MAX) /* the first vertex of the shell's lowest triangle */
            probe[sh] = m->T[3 * t];
        if (!closed[sh])
            continue;
        svam__tri_box(m, t, bb + 6 * n);
        xmax = bb[6 * n + 3] > xmax ? bb[6 * n + 3] : xmax;
        tri[n++] = (uint32_t)t;
    }
    if (st == SVAM_OK && n)
        st = svam__bvh_build(ctx, bb, n, &bvh);
    if (st == SVAM_OK && n) {
        q.m = m;
        q.tp = tp;
        q.tri = tri;
        for (s = 0; s < ns && st == SVAM_OK; s++) {
            double box[6];
            int k;
            if (probe[s] == UINT32_MAX)
                continue;
            q.p = m->V + 3 * (size_t)probe[s];
            q.self = s;
            q.parity = 0;
            for (k = 0; k < 3; k++)
                box[k] = box[k + 3] = q.p[k];
            box[3] = xmax > box[0] ? xmax : box[0];
            st = svam__bvh_query(ctx, &bvh, box, parity_hit, &q);
            par[s] = q.parity;
        }
    }
    svam__bvh_free(ctx, &bvh);
    svam__free(ctx, bb);
    svam__free(ctx, tri);
    svam__free(ctx, probe);
    if (st != SVAM_OK)
        memset(par, 0, ns);
    return st;
}

/* ---- diagnosis ---------------------------------------------------------------------- */

void svam_diagnose_options_init(svam_diagnose_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
}

static void report_init(svam_mesh_report *r)
{
    memset(r, 0, sizeof *r);
    r->struct_size = sizeof *r;
    r->first_boundary_edge[0] = r->first_boundary_edge[1] = SVAM_NONE;
    r->first_nonmanifold_edge[0] = r->first_nonmanifold_edge[1] = SVAM_NONE;
    r->first_misoriented_edge[0] = r->first_misoriented_edge[1] = SVAM_NONE;
    r->first_nonmanifold_vertex = SVAM_NONE;
    r->first_degenerate_triangle = SVAM_NONE;
    r->first_duplicate_triangle[0] = r->first_duplicate_triangle[1] = SVAM_NONE;
    r->first_intersecting_pair[0] = r->first_intersecting_pair[1] = SVAM_NONE;
    r->first_inverted_shell_triangle = SVAM_NONE;
}

static void set_first_edge(uint32_t *dst, const svam__topo *tp, uint32_t h)
{
    uint32_t a = SVAM__HE_FROM(tp, h), b = SVAM__HE_TO(tp, h);
    if (dst[0] != SVAM_NONE)
        return;
    dst[0] = tp->rep[a < b ? a : b];
    dst[1] = tp->rep[a < b ? b : a];
}

/* Edge counts; marks shells touching a boundary edge as open. */
static void classify_edges(const svam__topo *tp, svam_mesh_report *r, unsigned char *open)
{
    size_t e;
    for (e = 0; e < tp->ne; e++) {
        uint32_t i0 = tp->edge[e], n = tp->edge[e + 1] - i0;
        uint32_t h0 = tp->he[i0];
        if (n == 1) {
            r->boundary_edges++;
            set_first_edge(r->first_boundary_edge, tp, h0);
            open[tp->shell[h0 / 3]] = 1;
        } else if (n > 2) {
            r->nonmanifold_edges++;
            set_first_edge(r->first_nonmanifold_edge, tp, h0);
        } else if (SVAM__HE_FROM(tp, h0) == SVAM__HE_FROM(tp, tp->he[i0 + 1])) {
            r->misoriented_edges++;
            set_first_edge(r->first_misoriented_edge, tp, h0);
        }
    }
}

/* corner of triangle t at welded vertex v */
static uint32_t corner_at(const svam__topo *tp, uint32_t t, uint32_t v)
{
    const uint32_t *f = tp->tw + 3 * (size_t)t;
    return 3 * t + (f[0] == v ? 0u : f[1] == v ? 1u : 2u);
}

/* Fans: corners at the same vertex joined through the edges at that vertex. */
static svam_status count_fans(svam_ctx *ctx, const svam__topo *tp, svam_mesh_report *r)
{
    svam__uf uf;
    uint32_t *fans;
    size_t e, c, v;
    svam_status st = svam__uf_init(ctx, &uf, 3 * tp->nt);
    if (st != SVAM_OK)
        return st;
    fans = (uint32_t *)svam__calloc(ctx, tp->nu, sizeof *fans);
    if (!fans) {
        svam__uf_free(ctx, &uf);
        return svam__nomem(ctx, "vertex fans");
    }
    for (e = 0; e < tp->ne; e++) {
        uint32_t i, h0 = tp->he[tp->edge[e]];
        uint32_t a = SVAM__HE_FROM(tp, h0), b = SVAM__HE_TO(tp, h0);
        for (i = tp->edge[e] + 1; i < tp->edge[e + 1]; i++) {
            uint32_t t = tp->he[i] / 3;
            svam__uf_union(&uf, corner_at(tp, h0 / 3, a), corner_at(tp, t, a));
            svam__uf_union(&uf, corner_at(tp, h0 / 3, b), corner_at(tp, t, b));
        }
    }
    for (c = 0; c < 3 * tp->nt; c++)
        if (!tp->cdeg[c / 3] && svam__uf_find(&uf, (uint32_t)c) == c)
            fans[tp->tw[c]]++;
    for (v = 0; v < tp->nu; v++)
        if (fans[v] > 1) {
            if (r->nonmanifold_vertices++ == 0)
                r->first_nonmanifold_vertex = tp->rep[v];
        }
    svam__free(ctx, fans);
    svam__uf_free(ctx, &uf);
    return SVAM_OK;
}

/* Sorted welded triple of triangle t */
static void sorted_triple(const svam__topo *tp, size_t t, uint32_t *abc)
{
    const uint32_t *f = tp->tw + 3 * t;
    uint32_t a = f[0], b = f[1], c = f[2], x;
    if (a > b)
        x = a, a = b, b = x;
    if (b > c)
        x = b, b = c, c = x;
    if (a > b)
        x = a, a = b, b = x;
    abc[0] = a, abc[1] = b, abc[2] = c;
}

svam_status svam__find_duplicates(svam_ctx *ctx, const svam__topo *tp, uint32_t *dup_of)
{
    uint32_t *tri, *a, *ord;
    uint64_t *bc;
    size_t t, n = 0, i, first = 0;
    uint32_t abc[3], prev[3] = {0, 0, 0};
    svam_status st = SVAM_OK;
    for (t = 0; t < tp->nt; t++)
        dup_of[t] = SVAM_NONE;
    tri = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *tri);
    a = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *a);
    ord = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *ord);
    bc = (uint64_t *)svam__malloc_array(ctx, tp->nt, sizeof *bc);
    if (!tri || !a || !ord || !bc) {
        st = svam__nomem(ctx, "duplicate triangles");
        goto done;
    }
    /* order by (a, b, c, t) of the sorted triple a < b < c */
    for (t = 0; t < tp->nt; t++) {
        if (tp->cdeg[t])
            continue;
        sorted_triple(tp, t, abc);
        tri[n] = (uint32_t)t;
        a[n] = abc[0];
        bc[n++] = (uint64_t)abc[1] << 32 | abc[2];
    }
    st = svam__bucket_sort(ctx, a, bc, n, tp->nu, ord);
    for (i = 0; st == SVAM_OK && i < n; i++) {
        uint32_t ti = tri[ord[i]];
        sorted_triple(tp, ti, abc);
        if (i > 0 && abc[0] == prev[0] && abc[1] == prev[1] && abc[2] == prev[2])
            dup_of[ti] = tri[ord[first]]; /* runs are in triangle order: first is earliest */
        else
            first = i;
        memcpy(prev, abc, sizeof prev);
    }
done:
    svam__free(ctx, tri);
    svam__free(ctx, a);
    svam__free(ctx, ord);
    svam__free(ctx, bc);
    if (st != SVAM_OK)
        for (t = 0; t < tp->nt; t++)
            dup_of[t] = SVAM_NONE;
    return st;
}

static svam_status count_duplicates(svam_ctx *ctx, const svam__topo *tp, svam_mesh_report *r)
{
    size_t t;
    svam_status st;
    uint32_t *dup_of = (uint32_t *)svam__malloc_array(ctx, tp->nt, sizeof *dup_of);
    if (!dup_of)
        return svam__nomem(ctx, "duplicate triangles");
    st = svam__find_duplicates(ctx, tp, dup_of);
    for (t = 0; st == SVAM_OK && t < tp->nt; t++)
        if (dup_of[t] != SVAM_NONE && r->duplicate_triangles++ == 0) {
            r->first_duplicate_triangle[0] = dup_of[t];
            r->first_duplicate_triangle[1] = (uint32_t)t;
        }
    svam__free(ctx, dup_of);
    return st;
}

typedef struct isect_state {
    svam_ctx *ctx;
    size_t pairs;        /* candidate pairs seen, for progress reports */
    const svam_mesh *m;
    const svam__topo *tp;
    const uint32_t *tri; /* BVH box index -> triangle */
    svam_mesh_report *r;
    svam__vec *list;     /* optional: every intersecting pair (a < b) as 2 uint32 */
} isect_state;

static svam_status isect_pair(void *user, uint32_t i, uint32_t j)
{
    isect_state *s = (isect_state *)user;
    uint32_t a = s->tri[i], b = s->tri[j], x;
    if ((++s->pairs & 0xFFFF) == 0) {
        /* a smooth mesh has about 9 candidate pairs per triangle: a rough estimate */
        double f = 0.3 + 0.7 * (double)s->pairs / (9.0 * (double)s->m->nt + 1.0);
        svam_status st = svam__progress(s->ctx, "self-intersections", f < 0.99 ? f : 0.99);
        if (st != SVAM_OK)
            return st;
    }
    if (a > b)
        x = a, a = b, b = x;
    if (improper_pair(s->m, s->tp, a, b)) {
        svam_mesh_report *r = s->r;
        if (r->self_intersections++ == 0 || a < r->first_intersecting_pair[0] ||
            (a == r->first_intersecting_pair[0] && b < r->first_intersecting_pair[1])) {
            r->first_intersecting_pair[0] = a;
            r->first_intersecting_pair[1] = b;
        }
        if (s->list) {
            uint32_t ab[2];
            ab[0] = a, ab[1] = b;
            return svam__vec_push(s->ctx, s->list, ab, 1);
        }
    }
    return SVAM_OK;
}

static svam_status count_intersections(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                                       const unsigned char *deg, svam_mesh_report *r,
                                       svam__vec *list)
{
    size_t t, n = 0;
    double *boxes;
    uint32_t *tri;
    svam__bvh bvh;
    isect_state s;
    svam_status st;
    boxes = (double *)svam__malloc_array(ctx, m->nt, 6 * sizeof *boxes);
    tri = (uint32_t *)svam__malloc_array(ctx, m->nt, sizeof *tri);
    if (!boxes || !tri) {
        svam__free(ctx, boxes);
        svam__free(ctx, tri);
        return svam__nomem(ctx, "self-intersection test");
    }
    for (t = 0; t < m->nt; t++) {
        if (deg[t])
            continue;
        svam__tri_box(m, t, boxes + 6 * n);
        tri[n++] = (uint32_t)t;
    }
    st = svam__bvh_build(ctx, boxes, n, &bvh);
    svam__free(ctx, boxes);
    if (st == SVAM_OK) {
        s.ctx = ctx;
        s.pairs = 0;
        s.m = m;
        s.tp = tp;
        s.tri = tri;
        s.r = r;
        s.list = list;
        st = svam__bvh_self_pairs(ctx, &bvh, isect_pair, &s);
        svam__bvh_free(ctx, &bvh);
    }
    svam__free(ctx, tri);
    r->self_intersections_tested = (st == SVAM_OK);
    return st;
}

/* compensated fallback: terms about the bbox centre (coordinates out of exact range) */
static void shell_volumes_compensated(const svam_mesh *m, const svam__topo *tp, double *vol)
{
    double bb[6], o[3], *sum = vol + tp->nshells; /* #ns×2 scratch after the results */
    size_t t, s;
    int k;
    svam_mesh_bbox(m, bb);
    for (k = 0; k < 3; k++)
        o[k] = 0.5 * (bb[k] + bb[k + 3]);
    memset(sum, 0, 2 * tp->nshells * sizeof *sum);
    for (t = 0; t < tp->nt; t++) {
        const uint32_t *f = m->T + 3 * t;
        if (tp->shell[t] == SVAM_NONE)
            continue;
        svam__sum_add(sum + 2 * (size_t)tp->shell[t],
                      svam__det_rel(m->V + 3 * (size_t)f[0], m->V + 3 * (size_t)f[1],
                                    m->V + 3 * (size_t)f[2], o));
    }
    for (s = 0; s < tp->nshells; s++)
        vol[s] = (sum[2 * s] + sum[2 * s + 1]) / 6.0;
}

svam_status svam__shell_volumes(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                                double *vol, double *total)
{
    uint32_t *start, *tri;
    svam__xsum all, one;
    size_t s, i;
    svam_status st;
    if (!svam__exact_range(m)) {
        double *tmp = (double *)svam__malloc_array(ctx, tp->nshells, 3 * sizeof *tmp);
        if (!tmp)
            return svam__nomem(ctx, "shell volumes");
        shell_volumes_compensated(m, tp, tmp);
        memcpy(vol, tmp, tp->nshells * sizeof *vol);
        svam__free(ctx, tmp);
        if (total)
            *total = svam_mesh_volume(m);
        return SVAM_OK;
    }
    st = svam__group_by_shell(ctx, tp, &start, &tri);
    if (st != SVAM_OK)
        return st;
    /* combinatorially degenerate triangles have two equal rows: their exact det is 0,
     * so the shells' exact sums add up to the whole mesh's */
    svam__xsum_init(&all);
    for (s = 0; s < tp->nshells; s++) {
        svam__xsum_init(&one);
        for (i = start[s]; i < start[s + 1]; i++) {
            const uint32_t *f = m->T + 3 * (size_t)tri[i];
            svam__xsum_add_det(&one, m->V + 3 * (size_t)f[0], m->V + 3 * (size_t)f[1],
                               m->V + 3 * (size_t)f[2]);
        }
        vol[s] = svam__xsum_round(&one) / 6.0;
        svam__xsum_merge(&all, &one);
    }
    if (total)
        *total = svam__xsum_round(&all) / 6.0;
    svam__free(ctx, start);
    svam__free(ctx, tri);
    return SVAM_OK;
}

svam_status svam__shell_signs(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                              const unsigned char *open, const double *vol, int *sign_ok,
                              uint32_t *first_bad)
{
    unsigned char *closed, *par;
    size_t s, t, ns = tp->nshells;
    svam_status st;
    *first_bad = SVAM_NONE;
    closed = (unsigned char *)svam__malloc_array(ctx, ns, 1);
    par = (unsigned char *)svam__malloc_array(ctx, ns, 1);
    if (!closed || !par) {
        svam__free(ctx, closed);
        svam__free(ctx, par);
        return svam__nomem(ctx, "shell orientation");
    }
    for (s = 0; s < ns; s++)
        closed[s] = !open[s];
    st = svam__shell_parity(ctx, m, tp, closed, par);
    if (st == SVAM_OK) {
        for (s = 0; s < ns; s++) {
            double v = par[s] ? -vol[s] : vol[s];
            sign_ok[s] = v > 0 ? 1 : v < 0 ? -1 : 0;
        }
        for (t = 0; t < tp->nt && *first_bad == SVAM_NONE; t++)
            if (tp->shell[t] != SVAM_NONE && sign_ok[tp->shell[t]] != 1)
                *first_bad = (uint32_t)t;
    }
    svam__free(ctx, closed);
    svam__free(ctx, par);
    return st;
}

static svam_status diagnose_topology(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                                     const svam_diagnose_options *opt, svam_mesh_report *r,
                                     svam__vec *pairs)
{
    unsigned char *deg, *open, *used;
    int *sign_ok = NULL;
    double *vol = NULL;
    size_t t, v;
    svam_status st = SVAM_OK;
    deg = (unsigned char *)svam__malloc_array(ctx, m->nt, 1);
    open = (unsigned char *)svam__calloc(ctx, tp->nshells, 1);
    used = (unsigned char *)svam__calloc(ctx, tp->nu, 1);
    if (!deg || !open || !used) {
        st = svam__nomem(ctx, "diagnosis");
        goto done;
    }
    r->vertices = tp->nu;
    for (t = 0; t < 3 * m->nt; t++)
        used[tp->tw[t]] = 1;
    for (v = 0; v < tp->nu; v++)
        r->unreferenced_vertices += !used[v];
    for (t = 0; t < m->nt; t++) {
        const uint32_t *f = m->T + 3 * t;
        deg[t] = tp->cdeg[t] || svam__collinear3(m->V + 3 * (size_t)f[0], m->V + 3 * (size_t)f[1],
                                                 m->V + 3 * (size_t)f[2]);
        if (deg[t] && r->degenerate_triangles++ == 0)
            r->first_degenerate_triangle = (uint32_t)t;
    }
    classify_edges(tp, r, open);
    r->shells = tp->nshells;
    r->closed = m->nt > 0 && r->boundary_edges == 0;
    r->oriented = r->misoriented_edges == 0;
    st = count_fans(ctx, tp, r);
    if (st == SVAM_OK)
        st = count_duplicates(ctx, tp, r);
    if (st == SVAM_OK) {
        vol = (double *)svam__malloc_array(ctx, tp->nshells, sizeof *vol);
        st = vol ? svam__shell_volumes(ctx, m, tp, vol, &r->volume)
                 : svam__nomem(ctx, "diagnosis");
    }
    if (st == SVAM_OK && r->closed && r->oriented) {
        sign_ok = (int *)svam__malloc_array(ctx, tp->nshells, sizeof *sign_ok);
        if (!sign_ok)
            st = svam__nomem(ctx, "diagnosis");
        else
            st = svam__shell_signs(ctx, m, tp, open, vol, sign_ok,
                                   &r->first_inverted_shell_triangle);
        r->outward = st == SVAM_OK && tp->nshells > 0 &&
                     r->first_inverted_shell_triangle == SVAM_NONE;
    }
    if (st == SVAM_OK && !(opt && opt->skip_self_intersections)) {
        st = svam__progress(ctx, "self-intersections", 0.3);
        if (st == SVAM_OK)
            st = count_intersections(ctx, m, tp, deg, r, pairs);
    }
    if (st == SVAM_OK)
        st = svam__progress(ctx, "diagnose", 1.0);
done:
    svam__free(ctx, deg);
    svam__free(ctx, open);
    svam__free(ctx, used);
    svam__free(ctx, sign_ok);
    svam__free(ctx, vol);
    return st;
}

static svam_status diagnose(svam_ctx *ctx, const svam_mesh *m, const svam_diagnose_options *opt,
                            svam_mesh_report *out, svam__vec *pairs)
{
    svam__topo tp;
    svam_status st;
    report_init(out);
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_diagnose_options")) {
        memset(out, 0, sizeof *out);
        return SVAM_E_INVALID_ARG;
    }
    st = svam__progress(ctx, "diagnose", 0.0);
    if (st == SVAM_OK)
        st = svam__topo_build(ctx, m, &tp);
    if (st == SVAM_OK) {
        out->triangles = m->nt;
        svam_mesh_bbox(m, out->bbox);
        st = diagnose_topology(ctx, m, &tp, opt, out, pairs);
        svam__topo_free(ctx, &tp);
    }
    if (st != SVAM_OK)
        memset(out, 0, sizeof *out);
    return st;
}

svam_status svam_mesh_diagnose(svam_ctx *ctx, const svam_mesh *m,
                               const svam_diagnose_options *opt, svam_mesh_report *out)
{
    return diagnose(ctx, m, opt, out, NULL);
}

svam_status svam__mesh_diagnose_listing(svam_ctx *ctx, const svam_mesh *m, svam_mesh_report *out,
                                        svam__vec *pairs)
{
    return diagnose(ctx, m, NULL, out, pairs);
}

int svam_mesh_report_is_solid(const svam_mesh_report *r)
{
    return r->triangles > 0 && r->closed && r->oriented && r->outward &&
           r->nonmanifold_edges == 0 && r->nonmanifold_vertices == 0 &&
           r->degenerate_triangles == 0 && r->duplicate_triangles == 0 &&
           r->self_intersections == 0;
}

static const char *plural(size_t n, const char *one, const char *many)
{
    return n == 1 ? one : many;
}

void svam_mesh_report_describe(const svam_mesh_report *r, char *buf, size_t size)
{
    if (size == 0)
        return;
    if (r->triangles == 0)
        snprintf(buf, size, "the mesh has no triangles");
    else if (r->boundary_edges)
        snprintf(buf, size, "%zu boundary %s, the mesh is open (first: vertices %lu-%lu)",
                 r->boundary_edges, plural(r->boundary_edges, "edge", "edges"),
                 (unsigned long)r->first_boundary_edge[0],
                 (unsigned long)r->first_boundary_edge[1]);
    else if (r->nonmanifold_edges)
        snprintf(buf, size, "%zu non-manifold %s, used by more than two triangles "
                 "(first: vertices %lu-%lu)", r->nonmanifold_edges,
                 plural(r->nonmanifold_edges, "edge", "edges"),
                 (unsigned long)r->first_nonmanifold_edge[0],
                 (unsigned long)r->first_nonmanifold_edge[1]);
    else if (r->misoriented_edges)
        snprintf(buf, size, "%zu misoriented %s, used twice in the same direction: "
                 "neighbouring triangles disagree on the outside (first: vertices %lu-%lu)",
                 r->misoriented_edges, plural(r->misoriented_edges, "edge", "edges"),
                 (unsigned long)r->first_misoriented_edge[0],
                 (unsigned long)r->first_misoriented_edge[1]);
    else if (r->nonmanifold_vertices)
        snprintf(buf, size, "%zu non-manifold %s where separate sheets touch (first: vertex %lu)",
                 r->nonmanifold_vertices, plural(r->nonmanifold_vertices, "vertex", "vertices"),
                 (unsigned long)r->first_nonmanifold_vertex);
    else if (r->degenerate_triangles)
        snprintf(buf, size, "%zu degenerate %s with a repeated vertex or zero area "
                 "(first: triangle %lu)", r->degenerate_triangles,
                 plural(r->degenerate_triangles, "triangle", "triangles"),
                 (unsigned long)r->first_degenerate_triangle);
    else if (r->duplicate_triangles)
        snprintf(buf, size, "%zu duplicate %s (first: triangles %lu and %lu)",
                 r->duplicate_triangles, plural(r->duplicate_triangles, "triangle", "triangles"),
                 (unsigned long)r->first_duplicate_triangle[0],
                 (unsigned long)r->first_duplicate_triangle[1]);
    else if (r->self_intersections)
        snprintf(buf, size, "%zu self-intersecting triangle %s (first: triangles %lu and %lu)",
                 r->self_intersections, plural(r->self_intersections, "pair", "pairs"),
                 (unsigned long)r->first_intersecting_pair[0],
                 (unsigned long)r->first_intersecting_pair[1]);
    else if (!r->outward)
        snprintf(buf, size, "the mesh is inside out (signed volume %.17g; the shell of "
                 "triangle %lu faces the wrong way)", r->volume,
                 (unsigned long)r->first_inverted_shell_triangle);
    else
        snprintf(buf, size, "valid solid");
}

svam_status svam_mesh_require_solid(svam_ctx *ctx, const svam_mesh *m, const char *what)
{
    svam_mesh_report r;
    char text[SVAM_MESSAGE_SIZE];
    svam_status st = svam_mesh_diagnose(ctx, m, NULL, &r);
    if (!what)
        what = "mesh";
    if (st != SVAM_OK)
        return svam__prefix(ctx, st, "%s", what);
    if (svam_mesh_report_is_solid(&r))
        return SVAM_OK;
    svam_mesh_report_describe(&r, text, sizeof text);
    return svam__fail(ctx, SVAM_E_BAD_MESH, "%s: %s", what, text);
}
