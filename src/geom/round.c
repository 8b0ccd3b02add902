/* geom/round.c — rounding solids to float32 coordinates (what binary STL stores) without
 * breaking them.
 *
 * Rounding every coordinate to the nearest float moves a vertex by at most half a float
 * ulp, which is harmless for well-shaped triangles but can fold a needle (a triangle with
 * a tiny angle, as a Boolean leaves where a cut passes close to a vertex) over its
 * neighbour: the rounded mesh then intersects itself. The repair here is local and
 * topological: every triangle in a self-intersecting pair, or made degenerate by the
 * rounding, gets an edge collapsed (both ends already sit on float points, so the
 * collapse keeps the mesh on the float lattice), under the link condition, so the mesh
 * stays a closed 2-manifold. The triangles around each collapse are then tested again
 * exactly against all triangles near them, until no defect is left or the pass budget is
 * spent, and a last exact diagnosis of the topology confirms.
 *
 * Several meshes are rounded together, with one vertex table: a vertex that several of
 * them share (the interface between two material solids) is collapsed in all of them at
 * once, so shared surfaces stay identical.
 *
 * Based on: the idea of snap rounding followed by local repair (Hobby 1999, "Practical
 * segment intersection with finite precision output"; Devillers, Lazard & Lenhardt 2018,
 * "3D snap rounding"), with edge collapses under the link condition of Dey, Edelsbrunner,
 * Guha & Nekhayev 1999 ("Topology preserving edge contraction").
 */
#include "geom/round_internal.h"

#include "svam/predicates.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define ROUND_MAX_PASSES 12

uint32_t svam__round_root(uint32_t *alias, uint32_t v)
{
    while (alias[v] != v) {
        alias[v] = alias[alias[v]];
        v = alias[v];
    }
    return v;
}

/* Map every triangle through alias and drop the ones that repeat a vertex. */
void svam__round_compact(rstate *S, rmesh *m)
{
    size_t t, w = 0;
    for (t = 0; t < m->nt; t++) {
        uint32_t a = svam__round_root(S->alias, m->T[3 * t]), b = svam__round_root(S->alias, m->T[3 * t + 1]);
        uint32_t c = svam__round_root(S->alias, m->T[3 * t + 2]);
        if (a == b || b == c || c == a)
            continue;
        m->T[3 * w] = a, m->T[3 * w + 1] = b, m->T[3 * w + 2] = c;
        w++;
    }
    m->nt = w;
}

svam_status svam__round_incidence(rstate *S, rmesh *m)
{
    size_t i;
    svam__free(S->ctx, m->off);
    svam__free(S->ctx, m->inc);
    m->off = (uint32_t *)svam__calloc(S->ctx, S->ng + 1, sizeof *m->off);
    m->inc = (uint32_t *)svam__malloc_array(S->ctx, 3 * m->nt + 1, sizeof *m->inc);
    if (!m->off || !m->inc)
        return svam__nomem(S->ctx, "float rounding");
    for (i = 0; i < 3 * m->nt; i++)
        m->off[m->T[i] + 1]++;
    for (i = 0; i < S->ng; i++)
        m->off[i + 1] += m->off[i];
    for (i = 0; i < 3 * m->nt; i++)
        m->inc[m->off[m->T[i]]++] = (uint32_t)(i / 3);
    for (i = S->ng; i > 0; i--)
        m->off[i] = m->off[i - 1];
    m->off[0] = 0;
    return SVAM_OK;
}

int svam__round_tri_has(const uint32_t *f, uint32_t v)
{
    return f[0] == v || f[1] == v || f[2] == v;
}

void svam__round_tri_normal(const double *a, const double *b, const double *c, double n[3])
{
    double e1[3], e2[3];
    int k;
    for (k = 0; k < 3; k++)
        e1[k] = b[k] - a[k], e2[k] = c[k] - a[k];
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}


/* Link condition for collapsing edge (u, v) in one mesh: the vertices adjacent to both u
 * and v are exactly the apexes of the (two) triangles on the edge. A mesh that uses u
 * and v without the edge would be pinched by the merge: refused. */
static int link_ok(const rmesh *m, uint32_t u, uint32_t v)
{
    uint32_t i, j, apex[2], napex = 0;
    int uses_u = m->off[u] < m->off[u + 1], uses_v = m->off[v] < m->off[v + 1];
    if (!uses_u || !uses_v)
        return 1;
    for (i = m->off[u]; i < m->off[u + 1]; i++) {
        const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
        if (!svam__round_tri_has(f, v))
            continue;
        if (napex == 2)
            return 0; /* a non-manifold edge */
        apex[napex++] = f[0] != u && f[0] != v ? f[0] : f[1] != u && f[1] != v ? f[1] : f[2];
    }
    if (napex != 2 || apex[0] == apex[1])
        return 0;
    /* every common neighbour must be one of the apexes */
    for (i = m->off[u]; i < m->off[u + 1]; i++) {
        const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
        int k;
        for (k = 0; k < 3; k++) {
            uint32_t w = f[k];
            if (w == u || w == v || w == apex[0] || w == apex[1])
                continue;
            for (j = m->off[v]; j < m->off[v + 1]; j++)
                if (svam__round_tri_has(m->T + 3 * (size_t)m->inc[j], w))
                    return 0;
        }
    }
    return 1;
}

/* det[q0-o, q1-o, q2-o] - det[p0-o, p1-o, p2-o]: 6 × the volume the triangle's move
 * adds to the solid (its cone from o changes by that much). */
static double det3_about(const double *const p[3], const double *const q[3], const double *o)
{
    double a[3][3], b[3][3];
    int i, k;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++)
            a[i][k] = p[i][k] - o[k], b[i][k] = q[i][k] - o[k];
    return (b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) -
            b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0]) +
            b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0])) -
           (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
            a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
            a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]));
}

/* Moving u onto v: every triangle of u that survives (does not contain v) must keep its
 * facing (a positive dot product of old and new normals, well away from 90 degrees) and
 * stay non-degenerate; *dvol gets the change of the enclosed volume (times 6) and *area
 * the area of the moved triangles: their ratio is how far the surface moves on average.
 * A guard only: the exact check after the pass decides. */
static int move_ok(const rstate *S, const rmesh *m, uint32_t u, uint32_t v, double *dvol,
                   double *area)
{
    uint32_t i;
    for (i = m->off[u]; i < m->off[u + 1]; i++) {
        const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
        const double *p[3], *q[3];
        double n0[3], n1[3], d, l0, l1;
        int k;
        for (k = 0; k < 3; k++) {
            p[k] = S->P + 3 * (size_t)f[k];
            q[k] = f[k] == u ? S->P + 3 * (size_t)v : p[k];
        }
        /* the swept volume: det of the triangle before minus after, about u's old place */
        *dvol += det3_about(p, q, S->P + 3 * (size_t)u);
        if (svam__round_tri_has(f, v))
            continue;
        svam__round_tri_normal(p[0], p[1], p[2], n0);
        svam__round_tri_normal(q[0], q[1], q[2], n1);
        d = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
        l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
        *area += 0.5 * l0;
        l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
        if (!(l1 > 0) || !(d > 0.5 * l0 * l1))
            return 0;
        if (svam__collinear3(q[0], q[1], q[2]))
            return 0;
    }
    return 1;
}

static double dist2(const double *a, const double *b)
{
    double d = 0;
    int k;
    for (k = 0; k < 3; k++)
        d += (a[k] - b[k]) * (a[k] - b[k]);
    return d;
}

/* Collapse one edge of triangle f (global ids), u merging into v in every mesh at once:
 * of the six (edge, direction) choices that keep every mesh manifold and every surviving
 * triangle's facing, the one that changes the enclosed volumes least, then the shortest.
 * A choice that moves the surface around u by more than S->max_disp on average is
 * refused: the repair may only undo what the rounding did, never reshape the solid
 * (moving a vertex inside a flat region is free, folding a corner in is not). Vertices
 * already touched in this pass are left for the next one (their incidence lists are
 * stale). 1 = collapsed. */
static int collapse_in_triangle(rstate *S, const uint32_t *f, uint32_t pass)
{
    uint32_t best_u = 0, best_v = 0;
    double best_dv = HUGE_VAL, best_len = HUGE_VAL;
    int i, dir, found = 0;
    size_t k;
    for (i = 0; i < 3; i++) {
        uint32_t a = f[i], b = f[(i + 1) % 3];
        double len = dist2(S->P + 3 * (size_t)a, S->P + 3 * (size_t)b);
        if (S->mark[a] == pass || S->mark[b] == pass)
            continue;
        for (dir = 0; dir < 2; dir++) {
            uint32_t u = dir ? b : a, v = dir ? a : b;
            double worst = 0;
            int ok = 1;
            for (k = 0; k < S->n && ok; k++) {
                double dv = 0, area = 0;
                ok = link_ok(&S->m[k], u, v) && move_ok(S, &S->m[k], u, v, &dv, &area);
                if (fabs(dv) / 6.0 > S->max_disp * area)
                    ok = 0;
                if (fabs(dv) > worst)
                    worst = fabs(dv);
            }
            if (!ok)
                continue;
            if (worst < best_dv || (worst == best_dv && len < best_len)) {
                best_dv = worst, best_len = len, best_u = u, best_v = v;
                found = 1;
            }
        }
    }
    if (!found)
        return 0;
    S->alias[best_u] = best_v;
    /* the one-rings of u and v changed: stamp them so this pass leaves them alone */
    for (k = 0; k < S->n; k++) {
        const rmesh *m = &S->m[k];
        uint32_t e, w;
        for (w = 0; w < 2; w++) {
            uint32_t x = w ? best_v : best_u;
            for (e = m->off[x]; e < m->off[x + 1]; e++) {
                const uint32_t *g = m->T + 3 * (size_t)m->inc[e];
                S->mark[g[0]] = S->mark[g[1]] = S->mark[g[2]] = pass;
            }
        }
    }
    S->mark[best_u] = S->mark[best_v] = pass;
    return 1;
}

svam_status svam__round_grow(rstate *S)
{
    size_t cap = S->cap < 16 ? 16 : 2 * S->cap;
    double *P;
    uint32_t *alias, *mark;
    if (S->ng < S->cap)
        return SVAM_OK;
    P = (double *)svam__realloc_array(S->ctx, S->P, 3 * cap, sizeof *P);
    if (!P)
        return svam__nomem(S->ctx, "float rounding");
    S->P = P;
    alias = (uint32_t *)svam__realloc_array(S->ctx, S->alias, cap, sizeof *alias);
    if (!alias)
        return svam__nomem(S->ctx, "float rounding");
    S->alias = alias;
    mark = (uint32_t *)svam__realloc_array(S->ctx, S->mark, cap, sizeof *mark);
    if (!mark)
        return svam__nomem(S->ctx, "float rounding");
    S->mark = mark;
    S->cap = cap;
    return SVAM_OK;
}

/* Mesh k of the state as an svam_mesh viewing the global positions (T is borrowed). */
static svam_mesh view(const rstate *S, const rmesh *m)
{
    svam_mesh v;
    v.V = S->P;
    v.nv = S->ng;
    v.T = m->T;
    v.nt = m->nt;
    return v;
}

/* ---- local re-check after a pass of collapses -----------------------------------------
 * A collapse keeps the topology (link condition), so only the triangles around moved
 * vertices can have become degenerate or started to cross another one: those are tested
 * against the triangles near them; the topology itself is diagnosed once at the end. */

typedef struct local_hit {
    const rstate *S;
    const rmesh *m;
    uint32_t t;
    svam__vec *pairs;
    svam_ctx *ctx;
} local_hit;

static svam_status local_pair(void *user, uint32_t s)
{
    local_hit *h = (local_hit *)user;
    const uint32_t *a = h->m->T + 3 * (size_t)h->t, *b = h->m->T + 3 * (size_t)s;
    const double *A[3], *B[3];
    uint64_t ia[3], ib[3];
    int k;
    if (s == h->t)
        return SVAM_OK;
    for (k = 0; k < 3; k++) {
        A[k] = h->S->P + 3 * (size_t)a[k], ia[k] = a[k];
        B[k] = h->S->P + 3 * (size_t)b[k], ib[k] = b[k];
    }
    if (svam_tri_tri_improper(A, ia, B, ib)) {
        uint32_t ab[2];
        ab[0] = h->t < s ? h->t : s, ab[1] = h->t < s ? s : h->t;
        return svam__vec_push(h->ctx, h->pairs, ab, 1);
    }
    return SVAM_OK;
}

/* Pairs (into pairs) and degenerate triangles (*ndeg) among the triangles of m touching a
 * vertex stamped in pass `stamp`. */
static svam_status local_defects(rstate *S, const rmesh *m, uint32_t stamp, svam__vec *pairs,
                                 size_t *ndeg)
{
    double *boxes = (double *)svam__malloc_array(S->ctx, 6 * (m->nt ? m->nt : 1), sizeof(double));
    svam_mesh v = view(S, m);
    svam__bvh bvh;
    svam_status st;
    size_t t;
    *ndeg = 0;
    memset(&bvh, 0, sizeof bvh);
    if (!boxes)
        return svam__nomem(S->ctx, "float rounding");
    for (t = 0; t < m->nt; t++)
        svam__tri_box(&v, t, boxes + 6 * t);
    st = svam__bvh_build(S->ctx, boxes, m->nt, &bvh);
    for (t = 0; st == SVAM_OK && t < m->nt; t++) {
        const uint32_t *f = m->T + 3 * t;
        local_hit h;
        if (S->mark[f[0]] != stamp && S->mark[f[1]] != stamp && S->mark[f[2]] != stamp)
            continue;
        if (svam__collinear3(S->P + 3 * (size_t)f[0], S->P + 3 * (size_t)f[1],
                             S->P + 3 * (size_t)f[2]))
            ++*ndeg;
        h.S = S, h.m = m, h.t = (uint32_t)t, h.pairs = pairs, h.ctx = S->ctx;
        st = svam__bvh_query(S->ctx, &bvh, boxes + 6 * t, local_pair, &h);
    }
    svam__bvh_free(S->ctx, &bvh);
    svam__free(S->ctx, boxes);
    return st;
}

/* ---- nudging a vertex to a neighbouring float point ----------------------------------
 * A flat sliver (a triangle thinner than a float step but with long edges, as the
 * outline's faces get where a layer meets them at a grazing angle) can be turned over by
 * the rounding of its vertices; collapsing one of its long edges would move a vertex far
 * along the face and fold the triangles around it. Rounding to the nearest float is only
 * one choice: every float point within one ulp per coordinate is as good an output. Of
 * those, the one nearest the exact position at which no triangle around the vertex (in
 * any mesh) faces otherwise than it did before the rounding, nor is degenerate, is taken;
 * the exact check of the next pass decides as for a collapse. */

/* Smallest cosine, over the triangles of every mesh around v with v at q, between the
 * triangle's normal and its normal at the exact positions; -2 for a degenerate one. */
static double star_facing(const rstate *S, uint32_t v, const double *q)
{
    double worst = 1;
    size_t k;
    uint32_t i;
    int c;
    for (k = 0; k < S->n; k++) {
        const rmesh *m = &S->m[k];
        for (i = m->off[v]; i < m->off[v + 1]; i++) {
            const uint32_t *f = m->T + 3 * (size_t)m->inc[i];
            const double *a[3], *e[3];
            double n0[3], n1[3], l0, l1, d;
            for (c = 0; c < 3; c++) {
                if (f[c] >= S->ng0)
                    return -2; /* a vertex split off later has no exact position here */
                a[c] = f[c] == v ? q : S->P + 3 * (size_t)f[c];
                e[c] = S->P0 + 3 * (size_t)f[c];
            }
            if (svam__collinear3(a[0], a[1], a[2]))
                return -2;
            svam__round_tri_normal(e[0], e[1], e[2], n0);
            svam__round_tri_normal(a[0], a[1], a[2], n1);
            l0 = sqrt(n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2]);
            l1 = sqrt(n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2]);
            d = l0 > 0 && l1 > 0 ? (n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2]) / (l0 * l1)
                                 : -2;
            worst = d < worst ? d : worst;
        }
    }
    return worst;
}

/* Nudge one vertex of f whose rounding turned a triangle around it over. 1 = nudged. */
static int nudge_in_triangle(rstate *S, const uint32_t *f, uint32_t pass)
{
    int i;
    for (i = 0; i < 3; i++) {
        uint32_t v = f[i];
        const double *p = S->P + 3 * (size_t)v, *e;
        double q[3], best[3], best_d = HUGE_VAL;
        int dx, dy, dz, c;
        size_t k;
        if (v >= S->ng0 || S->mark[v] == pass || !(star_facing(S, v, p) <= 0))
            continue;
        e = S->P0 + 3 * (size_t)v;
        for (dx = -1; dx <= 1; dx++)
            for (dy = -1; dy <= 1; dy++)
                for (dz = -1; dz <= 1; dz++) {
                    const int o[3] = {dx, dy, dz};
                    double d = 0;
                    for (c = 0; c < 3; c++) {
                        float x = (float)p[c];
                        q[c] = o[c] ? (double)nextafterf(x, o[c] > 0 ? HUGE_VALF : -HUGE_VALF)
                                    : (double)x;
                        d += (q[c] - e[c]) * (q[c] - e[c]);
                    }
                    if ((dx || dy || dz) && d < best_d && star_facing(S, v, q) > 0)
                        best_d = d, memcpy(best, q, sizeof q);
                }
        if (best_d == HUGE_VAL)
            continue;
        memcpy(S->P + 3 * (size_t)v, best, sizeof best);
        for (k = 0; k < S->n; k++) { /* the one-ring changed: left alone for this pass */
            const rmesh *m = &S->m[k];
            uint32_t j;
            for (j = m->off[v]; j < m->off[v + 1]; j++) {
                const uint32_t *g = m->T + 3 * (size_t)m->inc[j];
                S->mark[g[0]] = S->mark[g[1]] = S->mark[g[2]] = pass;
            }
        }
        S->mark[v] = pass;
        S->nudged++;
        return 1;
    }
    return 0;
}

/* Repair one defective triangle: a nudge where the rounding turned it over, else a
 * collapse. */
static int repair_triangle(rstate *S, const uint32_t *f, uint32_t pass, size_t *collapses)
{
    if (S->to_float && nudge_in_triangle(S, f, pass))
        return 1;
    if (collapse_in_triangle(S, f, pass)) {
        ++*collapses;
        return 1;
    }
    return 0;
}

/* One pass: find the defects of every mesh — all of them (full: the exact check of
 * svam_mesh_diagnose) or only around the vertices the previous pass moved — and collapse
 * an edge at each. *clean = 1 when no defect was found; *progress = 0 when no collapse
 * was possible. */
static svam_status pass_once(rstate *S, uint32_t pass, int full, int *clean, int *progress,
                             size_t *collapses, char *why, size_t whysize)
{
    size_t k, i;
    svam_status st = SVAM_OK;
    *clean = 1, *progress = 0;
    for (k = 0; k < S->n && st == SVAM_OK; k++)
        st = svam__round_incidence(S, &S->m[k]);
    for (k = 0; k < S->n && st == SVAM_OK; k++) {
        rmesh *m = &S->m[k];
        svam__vec pairs;
        size_t ndeg = 0;
        int bad;
        if (m->nt == 0)
            continue;
        svam__vec_init(&pairs, 2 * sizeof(uint32_t));
        if (full) {
            svam_mesh v = view(S, m);
            svam_mesh_report r;
            st = svam__mesh_diagnose_listing(S->ctx, &v, &r, &pairs);
            bad = st == SVAM_OK && !svam_mesh_report_is_solid(&r);
            if (bad)
                svam_mesh_report_describe(&r, why, whysize);
            ndeg = bad ? r.degenerate_triangles : 0;
        } else {
            st = local_defects(S, m, pass - 1, &pairs, &ndeg);
            bad = st == SVAM_OK && (pairs.len > 0 || ndeg > 0);
            if (bad)
                snprintf(why, whysize, "%lu self-intersecting triangle pairs, %lu degenerate "
                         "triangles", (unsigned long)pairs.len, (unsigned long)ndeg);
        }
        if (bad) {
            *clean = 0;
            for (i = 0; ndeg && i < m->nt; i++) { /* triangles the rounding made degenerate */
                const uint32_t *f = m->T + 3 * i;
                if (svam__collinear3(S->P + 3 * (size_t)f[0], S->P + 3 * (size_t)f[1],
                                     S->P + 3 * (size_t)f[2]) &&
                    repair_triangle(S, f, pass, collapses))
                    *progress = 1;
            }
            for (i = 0; i < pairs.len; i++) {
                const uint32_t *ab = &SVAM__VEC_AT(&pairs, uint32_t, 2 * i);
                int j;
                for (j = 0; j < 2; j++)
                    if (repair_triangle(S, m->T + 3 * (size_t)ab[j], pass, collapses))
                        *progress = 1;
            }
        }
        svam__vec_free(S->ctx, &pairs);
    }
    if (st == SVAM_OK && *progress)
        for (k = 0; k < S->n; k++)
            svam__round_compact(S, &S->m[k]);
    return st;
}

/* Write mesh k back: only its used vertices, in the order of the global table (which is
 * the input order for a mesh that shares nothing: its numbering is kept). */
static svam_status write_back(rstate *S, const rmesh *m, uint32_t *local, svam_mesh *out)
{
    size_t i, nv = 0;
    svam_mesh r;
    memset(&r, 0, sizeof r);
    for (i = 0; i < S->ng; i++)
        local[i] = UINT32_MAX;
    for (i = 0; i < 3 * m->nt; i++)
        local[m->T[i]] = 0;
    for (i = 0; i < S->ng; i++)
        if (local[i] == 0)
            local[i] = (uint32_t)nv++;
    r.V = (double *)svam__malloc_array(S->ctx, 3 * (nv ? nv : 1), sizeof(double));
    r.T = (uint32_t *)svam__malloc_array(S->ctx, 3 * (m->nt ? m->nt : 1), sizeof(uint32_t));
    if (!r.V || !r.T) {
        svam_mesh_free(S->ctx, &r);
        return svam__nomem(S->ctx, "float rounding");
    }
    for (i = 0; i < 3 * m->nt; i++) {
        uint32_t g = m->T[i], l = local[g];
        r.T[i] = l;
        memcpy(r.V + 3 * (size_t)l, S->P + 3 * (size_t)g, 3 * sizeof(double));
    }
    r.nv = nv, r.nt = m->nt;
    *out = r;
    return SVAM_OK;
}

static void state_free(rstate *S)
{
    size_t k;
    if (S->m)
        for (k = 0; k < S->n; k++) {
            svam__free(S->ctx, S->m[k].T);
            svam__free(S->ctx, S->m[k].off);
            svam__free(S->ctx, S->m[k].inc);
        }
    svam__free(S->ctx, S->m);
    svam__free(S->ctx, S->P);
    svam__free(S->ctx, S->alias);
    svam__free(S->ctx, S->mark);
    svam__free(S->ctx, S->P0);
}

/* The global vertex table: all meshes' vertices welded by exact coordinates, rounded to
 * float (when S->to_float); vertices that round to the same float point are one vertex
 * from the start, except copies of one position that a mesh keeps apart where it touches
 * itself along edges (recorded in splits). */
static svam_status state_init(rstate *S, const svam_mesh *meshes, svam__vec *splits)
{
    size_t k, i, total = 0, base = 0, nu = 0;
    double *all;
    uint32_t *vid = NULL, *rep = NULL;
    svam_status st;
    for (k = 0; k < S->n; k++)
        total += meshes[k].nv;
    all = (double *)svam__malloc_array(S->ctx, 3 * (total ? total : 1), sizeof *all);
    S->m = (rmesh *)svam__calloc(S->ctx, S->n, sizeof *S->m);
    if (!all || !S->m) {
        svam__free(S->ctx, all);
        return svam__nomem(S->ctx, "float rounding");
    }
    for (k = 0; k < S->n; k++) {
        for (i = 0; i < 3 * meshes[k].nv; i++)
            all[3 * base + i] = S->to_float ? (double)(float)meshes[k].V[i] : meshes[k].V[i];
        base += meshes[k].nv;
    }
    st = svam__weld_exact(S->ctx, all, total, &vid, &rep, &nu);
    if (st == SVAM_OK) {
        S->ng = S->cap = nu;
        S->P = (double *)svam__malloc_array(S->ctx, 3 * (nu ? nu : 1), sizeof *S->P);
        S->alias = (uint32_t *)svam__malloc_array(S->ctx, nu ? nu : 1, sizeof *S->alias);
        S->mark = (uint32_t *)svam__calloc(S->ctx, nu ? nu : 1, sizeof *S->mark);
        if (!S->P || !S->alias || !S->mark)
            st = svam__nomem(S->ctx, "float rounding");
    }
    for (i = 0; st == SVAM_OK && i < nu; i++) {
        memcpy(S->P + 3 * i, all + 3 * (size_t)rep[i], 3 * sizeof(double));
        S->alias[i] = (uint32_t)i;
    }
    if (st == SVAM_OK) { /* the exact positions (of one of the vertices merged into each) */
        S->ng0 = nu;
        S->P0 = (double *)svam__malloc_array(S->ctx, 3 * (nu ? nu : 1), sizeof *S->P0);
        if (!S->P0)
            st = svam__nomem(S->ctx, "float rounding");
        for (k = 0, base = 0; st == SVAM_OK && k < S->n; k++) {
            for (i = 0; i < meshes[k].nv; i++)
                if (rep[vid[base + i]] == base + i)
                    memcpy(S->P0 + 3 * (size_t)vid[base + i], meshes[k].V + 3 * i,
                           3 * sizeof(double));
            base += meshes[k].nv;
        }
    }
    if (st == SVAM_OK) {
        double box[6] = {0, 0, 0, 0, 0, 0}, b[6], d2 = 0;
        int c, any = 0;
        for (k = 0; k < S->n; k++)
            if (meshes[k].nt) {
                svam_mesh_bbox(&meshes[k], any ? b : box);
                if (any++)
                    svam__box_grow(box, b);
            }
        for (c = 0; c < 3; c++)
            d2 += (box[c + 3] - box[c]) * (box[c + 3] - box[c]);
        S->max_disp = 1e-5 * sqrt(d2);
    }
    for (k = 0, base = 0; st == SVAM_OK && k < S->n; k++) {
        rmesh *m = &S->m[k];
        m->nt = meshes[k].nt;
        m->T = (uint32_t *)svam__malloc_array(S->ctx, 3 * (m->nt ? m->nt : 1), sizeof *m->T);
        if (!m->T) {
            st = svam__nomem(S->ctx, "float rounding");
            break;
        }
        for (i = 0; i < 3 * m->nt; i++)
            m->T[i] = vid[base + meshes[k].T[i]];
        base += meshes[k].nv;
    }
    if (st == SVAM_OK)
        st = svam__round_split_edge_contacts(S, meshes, splits);
    for (k = 0; st == SVAM_OK && k < S->n; k++)
        svam__round_compact(S, &S->m[k]);
    svam__free(S->ctx, all);
    svam__free(S->ctx, vid);
    svam__free(S->ctx, rep);
    return st;
}

/* The exact diagnosis of every mesh without the self-intersection test (which the local
 * passes made around every change): *ok = 0 and why filled when one is not a solid. */
static svam_status topology_holds(rstate *S, int *ok, char *why, size_t whysize)
{
    svam_diagnose_options d;
    svam_status st = SVAM_OK;
    size_t k;
    svam_diagnose_options_init(&d);
    d.skip_self_intersections = 1;
    *ok = 1;
    for (k = 0; k < S->n && st == SVAM_OK && *ok; k++) {
        svam_mesh v = view(S, &S->m[k]);
        svam_mesh_report r;
        if (v.nt == 0)
            continue;
        st = svam_mesh_diagnose(S->ctx, &v, &d, &r);
        if (st == SVAM_OK && !svam_mesh_report_is_solid(&r)) {
            *ok = 0;
            svam_mesh_report_describe(&r, why, whysize);
        }
    }
    return st;
}

static svam_status round_meshes(svam_ctx *ctx, svam_mesh *meshes, size_t n,
                                svam_round_report *rep, int to_float)
{
    rstate S;
    svam__vec splits;
    svam_round_report r;
    svam_status st = SVAM_OK;
    svam_mesh *out = NULL;
    uint32_t *local = NULL;
    uint32_t pass;
    size_t k;
    int clean = 0, progress = 0, full = 1;
    char why[200] = "";
    if (!ctx || (!meshes && n))
        return SVAM_E_INVALID_ARG;
    svam_round_report_init(&r);
    for (k = 0; k < n; k++) {
        st = svam__mesh_validate(ctx, &meshes[k]);
        if (st != SVAM_OK)
            return st;
    }
    memset(&S, 0, sizeof S);
    S.ctx = ctx, S.n = n, S.to_float = to_float;
    svam__round_splits_init(&splits);
    st = state_init(&S, meshes, &splits);
    if (st == SVAM_OK)
        st = svam__round_move_edge_copies(&S, &splits, &r.edge_copies_moved);
    svam__vec_free(ctx, &splits);
    if (st == SVAM_OK)
        st = svam__round_separate_point_sheets(&S, &r.sheets_separated);
    /* Pass 1 checks everything exactly; later passes test only the triangles around what
     * the last one moved (against every triangle near them), until that is clean. The
     * collapses keep the topology by construction; a last topology-only diagnosis
     * (closed, manifold, oriented, outward, no degenerate or duplicate triangle) makes
     * sure, and if it fails, full passes go on. */
    for (pass = 1; st == SVAM_OK && pass <= ROUND_MAX_PASSES; pass++) {
        int was_full = full;
        st = pass_once(&S, pass, full, &clean, &progress, &r.edges_collapsed, why, sizeof why);
        r.passes = pass;
        if (st == SVAM_OK && clean && !was_full) {
            st = topology_holds(&S, &clean, why, sizeof why);
            if (st == SVAM_OK && !clean) {
                full = 1;
                continue;
            }
        }
        if (st != SVAM_OK || clean || (!progress && was_full))
            break;
        full = !progress; /* stuck around the moved vertices: a full pass may find a way */
        st = svam__progress(ctx, "float rounding", (double)pass / ROUND_MAX_PASSES);
    }
    if (st == SVAM_OK && !clean)
        st = svam__fail(ctx, SVAM_E_GEOMETRY, "%s: mesh defects remain after %lu "
                        "edge collapses in %lu passes: %s",
                        to_float ? "float32 rounding" : "separating touching sheets", (unsigned long)r.edges_collapsed,
                        (unsigned long)r.passes, why);
    if (st == SVAM_OK) {
        out = (svam_mesh *)svam__calloc(ctx, n ? n : 1, sizeof *out);
        local = (uint32_t *)svam__malloc_array(ctx, S.ng ? S.ng : 1, sizeof *local);
        if (!out || !local)
            st = svam__nomem(ctx, "float rounding");
    }
    for (k = 0; st == SVAM_OK && k < n; k++)
        st = write_back(&S, &S.m[k], local, &out[k]);
    if (st == SVAM_OK)
        for (k = 0; k < n; k++) {
            svam_mesh_free(ctx, &meshes[k]);
            meshes[k] = out[k];
        }
    else if (out)
        for (k = 0; k < n; k++)
            svam_mesh_free(ctx, &out[k]);
    svam__free(ctx, out);
    svam__free(ctx, local);
    state_free(&S);
    r.vertices_nudged = S.nudged;
    if (st == SVAM_OK && rep) {
        size_t sz = rep->struct_size && rep->struct_size < sizeof r ? rep->struct_size : sizeof r;
        memcpy(rep, &r, sz);
    }
    return st;
}

void svam_round_report_init(svam_round_report *rep)
{
    memset(rep, 0, sizeof *rep);
    rep->struct_size = sizeof *rep;
}

svam_status svam_mesh_round_float32(svam_ctx *ctx, svam_mesh *meshes, size_t n,
                                    svam_round_report *rep)
{
    return round_meshes(ctx, meshes, n, rep, 1);
}

svam_status svam_mesh_separate_touching_sheets(svam_ctx *ctx, svam_mesh *meshes, size_t n,
                                               svam_round_report *rep)
{
    return round_meshes(ctx, meshes, n, rep, 0);
}
