/* voronoi/clean_guard.c — whether a local change of the interface complex (a collapse
 * a -> b, or a flip) keeps it embedded: no changed triangle meets a component or another
 * triangle of the complex, nothing lies in the tetrahedron a triangle sweeps (exact
 * predicates), and in the decimation pass the walls keep their clearance from the
 * component samples (floating-point distances).
 * Based on: the swept-volume test of a half-edge collapse (a changed triangle moves
 * through the tetrahedron of its old and new apex); exact triangle-triangle tests of
 * svam/predicates.h; closest point on a triangle by Voronoi regions (Ericson 2005,
 * Real-Time Collision Detection, 5.1.5). */
#include "voronoi/internal.h"
#include <math.h>
#include <string.h>

/* in the decimation pass a changed triangle keeps at least this fraction of its vertices'
 * distance to the nearest component sample */
#define CLEAR_RATIO 0.7

/* Closed tetrahedron p0..p3 (non-degenerate) contains q? */
static int in_tet(const double *p0, const double *p1, const double *p2, const double *p3,
                  const double *q)
{
    int o = svam_orient3d_sign(p0, p1, p2, p3), s0, s1, s2, s3;
    if (o == 0)
        return 0;
    s0 = svam_orient3d_sign(q, p1, p2, p3) * o;
    s1 = svam_orient3d_sign(p0, q, p2, p3) * o;
    s2 = svam_orient3d_sign(p0, p1, q, p3) * o;
    s3 = svam_orient3d_sign(p0, p1, p2, q) * o;
    return s0 >= 0 && s1 >= 0 && s2 >= 0 && s3 >= 0;
}

static int overlap(const double *a, const double *b)
{
    return a[0] <= b[3] && b[0] <= a[3] && a[1] <= b[4] && b[1] <= a[4] && a[2] <= b[5] &&
           b[2] <= a[5];
}

static int point_in_box(const double *p, const double *b)
{
    return p[0] >= b[0] && p[0] <= b[3] && p[1] >= b[1] && p[1] <= b[4] && p[2] >= b[2] &&
           p[2] <= b[5];
}

static void box_of_points(const double *const P[3], double box[6])
{
    int k, d;
    for (d = 0; d < 3; d++)
        box[d] = box[d + 3] = P[0][d];
    for (k = 1; k < 3; k++)
        for (d = 0; d < 3; d++) {
            box[d] = P[k][d] < box[d] ? P[k][d] : box[d];
            box[d + 3] = P[k][d] > box[d + 3] ? P[k][d] : box[d + 3];
        }
}

static svam_status comp_hit(void *user, uint32_t i)
{
    safety_q *q = (safety_q *)user;
    const cl_state *s = q->s;
    const svam_mesh *m = s->comp + s->ctris.tri_comp[i];
    const uint32_t *ct = m->T + 3 * (size_t)s->ctris.tri_local[i];
    const double *C[3], *F[3];
    int k, j;
    double cb[6];
    for (k = 0; k < 3; k++)
        C[k] = m->V + 3 * (size_t)ct[k];
    box_of_points(C, cb);
    for (j = 0; j < q->ntest; j++) {
        if (!overlap(cb, q->test_box[j])) /* disjoint boxes: no exact test needed */
            continue;
        for (k = 0; k < 3; k++)
            F[k] = cl_vx(s, q->test[j][k]);
        if (svam_tri_tri_intersect(C, F))
            goto refuse;
    }
    if (point_in_box(C[0], q->tet_box) &&
        in_tet(cl_vx(s, q->tet[0]), cl_vx(s, q->tet[1]), cl_vx(s, q->tet[2]), cl_vx(s, q->tet[3]), C[0]))
        goto refuse;
    return SVAM_OK;
refuse:
    q->refused = 1;
    return SVAM_E_GEOMETRY;
}

static svam_status complex_hit(void *user, uint32_t h)
{
    safety_q *q = (safety_q *)user;
    const cl_state *s = q->s;
    const uint32_t *hv = s->T + 3 * (size_t)h;
    const double *A[3], *B[3];
    uint64_t ia[3], ib[3];
    int k;
    if (!s->alive[h] || s->stamp[h] == s->cur_stamp)
        return SVAM_OK; /* the changed triangles: deleted or checked pairwise */
    double hb[6];
    for (k = 0; k < 3; k++) {
        A[k] = cl_vx(s, q->nt[k]), ia[k] = q->nt[k];
        B[k] = cl_vx(s, hv[k]), ib[k] = hv[k];
    }
    box_of_points(B, hb);
    if (overlap(hb, q->test_box[0]) && svam_tri_tri_improper(A, ia, B, ib))
        goto refuse;
    for (k = 0; k < 3; k++) {
        uint32_t p = hv[k];
        if (p != q->tet[0] && p != q->tet[1] && p != q->tet[2] && p != q->tet[3] &&
            point_in_box(B[k], q->tet_box) &&
            in_tet(cl_vx(s, q->tet[0]), cl_vx(s, q->tet[1]), cl_vx(s, q->tet[2]), cl_vx(s, q->tet[3]),
                   cl_vx(s, p)))
            goto refuse;
    }
    return SVAM_OK;
refuse:
    q->refused = 1;
    return SVAM_E_GEOMETRY;
}

/* Run the component and complex queries of q; *ok = 0 when refused. */
svam_status svam__clean_run_query(cl_state *s, safety_q *q, int *ok)
{
    svam_status st;
    int j;
    cl_box_of(s, q->tet, 4, q->tet_box);
    for (j = 0; j < q->ntest; j++)
        cl_box_of(s, q->test[j], 3, q->test_box[j]);
    q->s = s, q->refused = 0;
    st = svam__bvh_query(s->ctx, &s->ctris.bvh, q->tet_box, comp_hit, q);
    if (!q->refused && st == SVAM_OK)
        st = svam__bvh_query(s->ctx, &s->tbvh, q->tet_box, complex_hit, q);
    *ok = !q->refused;
    if (st && !q->refused)
        return svam__fail(s->ctx, st, "clean: BVH deeper than expected");
    return SVAM_OK;
}

int svam__clean_improper(const cl_state *s, const uint32_t *x, const uint32_t *y)
{
    const double *A[3], *B[3];
    uint64_t ia[3], ib[3];
    int k;
    for (k = 0; k < 3; k++) {
        A[k] = cl_vx(s, x[k]), ia[k] = x[k];
        B[k] = cl_vx(s, y[k]), ib[k] = y[k];
    }
    return svam_tri_tri_improper(A, ia, B, ib);
}

/* *ok = 1 safe, 0 refused. */
svam_status svam__clean_safety(cl_state *s, uint32_t a, uint32_t b, int *ok)
{
    size_t i, j;
    svam_status st;
    *ok = 0;
    for (i = 0; i < s->chg.len; i++) {
        safety_q q;
        int k, n = 0;
        uint32_t x = 0, y = 0;
        cl_new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, i), a, b, q.nt);
        for (k = 0; k < 3; k++)
            if (q.nt[k] != b)
                (n++ == 0 ? (x = q.nt[k]) : (y = q.nt[k]));
        q.tet[0] = a, q.tet[1] = b, q.tet[2] = x, q.tet[3] = y;
        memcpy(q.test[0], q.nt, sizeof q.nt);
        q.test[1][0] = a, q.test[1][1] = b, q.test[1][2] = x;
        q.test[2][0] = a, q.test[2][1] = b, q.test[2][2] = y;
        q.ntest = 3;
        if ((st = svam__clean_run_query(s, &q, ok)) || !*ok)
            return st;
        *ok = 0;
        for (j = 0; j < i; j++) {
            uint32_t mt[3];
            cl_new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, j), a, b, mt);
            if (svam__clean_improper(s, q.nt, mt))
                return SVAM_OK;
        }
    }
    *ok = 1;
    return SVAM_OK;
}


static double box_dist2(const double *b, const double *p)
{
    double d2 = 0;
    int k;
    for (k = 0; k < 3; k++) {
        double e = p[k] < b[k] ? b[k] - p[k] : p[k] > b[k + 3] ? p[k] - b[k + 3] : 0;
        d2 += e * e;
    }
    return d2;
}

/* Distance from vertex v to the nearest component sample (cached): branch and bound
 * over the sample BVH, nearer child first. */
double svam__clean_sample_dist(cl_state *s, uint32_t v)
{
    const svam__bvh *b = &s->sbvh;
    const double *p = cl_vx(s, v);
    uint32_t stk[128];
    size_t n = 0;
    double best2 = HUGE_VAL;
    if (s->sdist[v] >= 0)
        return s->sdist[v];
    if (b->nnodes)
        stk[n++] = 0;
    while (n) {
        uint32_t nd = stk[--n], i;
        if (box_dist2(b->nbox + 6 * (size_t)nd, p) >= best2)
            continue;
        if (b->left[nd] == SVAM_NONE) {
            for (i = b->first[nd]; i < b->first[nd] + b->count[nd]; i++) {
                double d = cl_dist(p, s->sites + 3 * (size_t)s->site_idx[b->perm[i]]);
                best2 = d * d < best2 ? d * d : best2;
            }
        } else if (n + 2 <= sizeof stk / sizeof stk[0]) {
            uint32_t l = b->left[nd], r = l + 1;
            if (box_dist2(b->nbox + 6 * (size_t)l, p) < box_dist2(b->nbox + 6 * (size_t)r, p))
                l = r, r = b->left[nd];
            stk[n++] = l, stk[n++] = r; /* the nearer one is popped first */
        }
    }
    s->sdist[v] = sqrt(best2);
    return s->sdist[v];
}

/* Distance from p to triangle abc (floating point; Ericson's region test). */
static double pt_tri_dist(const double *p, const double *a, const double *b, const double *c)
{
    double ab[3], ac[3], ap[3], bp[3], cp[3], d1, d2, d3, d4, d5, d6, va, vb, vc, den, v, w,
        q[3];
    int k;
    for (k = 0; k < 3; k++)
        ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k], bp[k] = p[k] - b[k],
        cp[k] = p[k] - c[k];
#define DOT(x, y) ((x)[0] * (y)[0] + (x)[1] * (y)[1] + (x)[2] * (y)[2])
    d1 = DOT(ab, ap), d2 = DOT(ac, ap), d3 = DOT(ab, bp), d4 = DOT(ac, bp), d5 = DOT(ab, cp),
    d6 = DOT(ac, cp);
#undef DOT
    if (d1 <= 0 && d2 <= 0)
        return cl_dist(p, a);
    if (d3 >= 0 && d4 <= d3)
        return cl_dist(p, b);
    if (d6 >= 0 && d5 <= d6)
        return cl_dist(p, c);
    vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        v = d1 / (d1 - d3);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + v * ab[k];
        return cl_dist(p, q);
    }
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        w = d2 / (d2 - d6);
        for (k = 0; k < 3; k++)
            q[k] = a[k] + w * ac[k];
        return cl_dist(p, q);
    }
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        for (k = 0; k < 3; k++)
            q[k] = b[k] + w * (c[k] - b[k]);
        return cl_dist(p, q);
    }
    den = 1.0 / (va + vb + vc), v = vb * den, w = vc * den;
    for (k = 0; k < 3; k++)
        q[k] = a[k] + ab[k] * v + ac[k] * w;
    return cl_dist(p, q);
}

typedef struct clear_q {
    const cl_state *s;
    const double *t[3];
    double need;
    int close;
} clear_q;

static svam_status clear_hit(void *user, uint32_t i)
{
    clear_q *q = (clear_q *)user;
    if (pt_tri_dist(q->s->sites + 3 * (size_t)q->s->site_idx[i], q->t[0], q->t[1], q->t[2]) <
        q->need) {
        q->close = 1;
        return SVAM_E_GEOMETRY;
    }
    return SVAM_OK;
}

/* The walls keep away from the components: triangle nt stays at least CLEAR_RATIO times
 * its vertices' sample distance from every sample. */
int svam__clean_tri_clear(cl_state *s, const uint32_t *nt)
{
    clear_q q;
    double box[6], m = HUGE_VAL;
    int k;
    if (!s->sbvh.n)
        return 1;
    for (k = 0; k < 3; k++) {
        double d = svam__clean_sample_dist(s, nt[k]);
        m = d < m ? d : m;
        q.t[k] = cl_vx(s, nt[k]);
    }
    q.s = s, q.need = CLEAR_RATIO * m, q.close = 0;
    cl_box_of(s, nt, 3, box);
    for (k = 0; k < 3; k++)
        box[k] -= q.need, box[k + 3] += q.need;
    return svam__bvh_query(s->ctx, &s->sbvh, box, clear_hit, &q) == SVAM_OK && !q.close;
}

int svam__clean_clearance_ok(cl_state *s, uint32_t a, uint32_t b)
{
    size_t i;
    for (i = 0; i < s->chg.len; i++) {
        uint32_t nt[3];
        cl_new_tri(s, SVAM__VEC_AT(&s->chg, uint32_t, i), a, b, nt);
        if (!svam__clean_tri_clear(s, nt))
            return 0;
    }
    return 1;
}

