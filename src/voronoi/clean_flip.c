/* voronoi/clean_flip.c — edge flips of the interface complex that raise the smallest
 * angle where the surface is nearly flat, between two triangles of the same two cells,
 * refused when unsafe (clean_guard.c).
 * Based on: the edge flip of Lawson 1977 (max-min angle), restricted to nearly coplanar
 * pairs so the cell surfaces keep their shape. */
#include "voronoi/internal.h"
#include <math.h>
#include <string.h>

/* Largest angle cosine of triangle p q r = cosine of its smallest angle. */
double svam__clean_max_cos(const double *p, const double *q, const double *r)
{
    const double *P[3];
    double m = -1;
    int k, j;
    P[0] = p, P[1] = q, P[2] = r;
    for (k = 0; k < 3; k++) {
        const double *o = P[k], *x = P[(k + 1) % 3], *y = P[(k + 2) % 3];
        double d = 0, lx = 0, ly = 0, c;
        for (j = 0; j < 3; j++) {
            double u = x[j] - o[j], v = y[j] - o[j];
            d += u * v, lx += u * u, ly += v * v;
        }
        c = d / sqrt(lx * ly);
        m = c > m ? c : m;
    }
    return m;
}

static uint32_t apex(const uint32_t *t, uint32_t u, uint32_t v)
{
    return t[0] != u && t[0] != v ? t[0] : t[1] != u && t[1] != v ? t[1] : t[2];
}

/* 1 if edge u -> v is directed so in triangle t */
static int directed(const uint32_t *t, uint32_t u, uint32_t v)
{
    int k;
    for (k = 0; k < 3; k++)
        if (t[k] == u && t[(k + 1) % 3] == v)
            return 1;
    return 0;
}

/* Flip the edge uv of the two triangles u v p, v u q (same cells) into u q p, q v p when
 * that raises the smallest angle, keeps the surface nearly flat and is safe. */
static svam_status try_flip(cl_state *s, uint32_t u, uint32_t v, int *done)
{
    uint32_t t1 = SVAM_NONE, t2 = SVAM_NONE, p, q, n1[3], n2[3], o1[3], o2[3];
    size_t i;
    int n = 0, ok;
    svam_status st;
    *done = 0;
    if (cl_popcount6(s->mask[u] & s->mask[v]) >= 2)
        return SVAM_OK;
    if ((st = svam__clean_star(s, u, &s->sa)))
        return st;
    for (i = 0; i < s->sa.len; i++) {
        uint32_t t = SVAM__VEC_AT(&s->sa, uint32_t, i);
        if (cl_tri_has(s->T + 3 * (size_t)t, v)) {
            if (++n > 2)
                return SVAM_OK;
            (n == 1 ? (t1 = t) : (t2 = t));
        }
    }
    if (n != 2 || s->L[2 * t1] != s->L[2 * t2] || s->L[2 * t1 + 1] != s->L[2 * t2 + 1])
        return SVAM_OK;
    if (!directed(s->T + 3 * (size_t)t1, u, v)) {
        uint32_t x = t1;
        t1 = t2, t2 = x;
    }
    if (!directed(s->T + 3 * (size_t)t1, u, v) || !directed(s->T + 3 * (size_t)t2, v, u))
        return SVAM_OK;
    memcpy(o1, s->T + 3 * (size_t)t1, sizeof o1);
    memcpy(o2, s->T + 3 * (size_t)t2, sizeof o2);
    p = apex(o1, u, v), q = apex(o2, u, v);
    if (p == q || !cl_turn_ok(s, o1, o2, s->cos_flip))
        return SVAM_OK;
    n1[0] = u, n1[1] = q, n1[2] = p;
    n2[0] = q, n2[1] = v, n2[2] = p;
    if (svam__collinear3(cl_vx(s, n1[0]), cl_vx(s, n1[1]), cl_vx(s, n1[2])) ||
        svam__collinear3(cl_vx(s, n2[0]), cl_vx(s, n2[1]), cl_vx(s, n2[2])))
        return SVAM_OK;
    {
        double mo1 = svam__clean_max_cos(cl_vx(s, o1[0]), cl_vx(s, o1[1]), cl_vx(s, o1[2]));
        double mo2 = svam__clean_max_cos(cl_vx(s, o2[0]), cl_vx(s, o2[1]), cl_vx(s, o2[2]));
        double mn1 = svam__clean_max_cos(cl_vx(s, n1[0]), cl_vx(s, n1[1]), cl_vx(s, n1[2]));
        double mn2 = svam__clean_max_cos(cl_vx(s, n2[0]), cl_vx(s, n2[1]), cl_vx(s, n2[2]));
        double mo = mo1 > mo2 ? mo1 : mo2, mn = mn1 > mn2 ? mn1 : mn2;
        if (!(mn < mo - 1e-6))
            return SVAM_OK;
    }
    if (!cl_turn_ok(s, n1, n2, s->cos_flip) || !cl_turn_ok(s, n1, o1, s->cos_flip) ||
        !cl_turn_ok(s, n1, o2, s->cos_flip) || !cl_turn_ok(s, n2, o1, s->cos_flip) ||
        !cl_turn_ok(s, n2, o2, s->cos_flip) || svam__clean_improper(s, n1, n2) ||
        !svam__clean_tri_clear(s, n1) || !svam__clean_tri_clear(s, n2))
        return SVAM_OK;
    if ((st = svam__clean_star(s, p, &s->sb)))
        return st;
    for (i = 0; i < s->sb.len; i++)
        if (cl_tri_has(s->T + 3 * (size_t)SVAM__VEC_AT(&s->sb, uint32_t, i), q))
            return SVAM_OK; /* pq is an edge already */
    if (++s->cur_stamp == 0) {
        memset(s->stamp, 0, s->nt * sizeof(uint32_t));
        s->cur_stamp = 1;
    }
    s->stamp[t1] = s->stamp[t2] = s->cur_stamp;
    for (i = 0; i < 2; i++) {
        safety_q sq;
        memcpy(sq.nt, i ? n2 : n1, sizeof sq.nt);
        sq.tet[0] = u, sq.tet[1] = v, sq.tet[2] = p, sq.tet[3] = q;
        memcpy(sq.test[0], sq.nt, sizeof sq.nt);
        sq.ntest = 1;
        if ((st = svam__clean_run_query(s, &sq, &ok)) || !ok)
            return st;
    }
    memcpy(s->T + 3 * (size_t)t1, n1, sizeof n1);
    memcpy(s->T + 3 * (size_t)t2, n2, sizeof n2);
    if ((st = svam__clean_vlist_push(s, q, t1)) || (st = svam__clean_vlist_push(s, p, t2)))
        return st;
    svam__clean_bvh_grow(s, t1), svam__clean_bvh_grow(s, t2);
    s->flipped++;
    *done = 1;
    return SVAM_OK;
}

svam_status svam__clean_flip_passes(cl_state *s)
{
    int pass;
    svam_status st;
    for (pass = 0; pass < 3 * CLEAN_MAX_PASSES; pass++) {
        size_t before = s->flipped, t;
        for (t = 0; t < s->nt; t++) {
            int k;
            for (k = 0; k < 3 && s->alive[t]; k++) {
                uint32_t u = s->T[3 * t + k], v = s->T[3 * t + (k + 1) % 3];
                int done;
                if (u < v && (st = try_flip(s, u, v, &done)))
                    return st;
            }
        }
        if (s->flipped == before)
            break;
    }
    return SVAM_OK;
}
