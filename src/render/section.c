/* render/section.c — exact plane sections of closed triangle meshes as oriented loops.
 * Based on: the classic per-triangle slicing of STL meshes (two crossing edges per cut
 * triangle), with Simulation of Simplicity's idea of a symbolic tie-break (a vertex on
 * the plane counts as above) and loops joined by combinatorial keys (mesh edge or
 * vertex), an Eulerian walk over the directed cut segments. */
#include "svam/render.h"
#include "core/internal.h"
#include <math.h>
#include <stdlib.h>

/* An intersection point's identity: mesh edge (a < b) or on-plane vertex (a == b). */
typedef struct key {
    uint32_t a, b;
} key;

/* A directed cut segment of one triangle: material on its left seen from +axis. */
typedef struct seg {
    key from, to;
    uint32_t from_below, to_below; /* the below vertex of an edge key (for the point) */
} seg;

static int key_cmp(key x, key y)
{
    if (x.a != y.a)
        return x.a < y.a ? -1 : 1;
    if (x.b != y.b)
        return x.b < y.b ? -1 : 1;
    return 0;
}

static int seg_cmp(const void *pa, const void *pb)
{
    const seg *x = (const seg *)pa, *y = (const seg *)pb;
    int c = key_cmp(x->from, y->from);
    return c ? c : key_cmp(x->to, y->to);
}

void svam_polygons_free(svam_ctx *ctx, svam_polygons *p)
{
    if (!p)
        return;
    svam__free(ctx, p->P);
    svam__free(ctx, p->start);
    memset(p, 0, sizeof *p);
}

double svam_polygon_area(const svam_polygons *p, size_t k)
{
    size_t i, s = p->start[k], e = p->start[k + 1], n = e - s;
    double sum = 0;
    for (i = 0; i < n; i++) {
        const double *a = p->P + 2 * (s + i), *b = p->P + 2 * (s + (i + 1) % n);
        sum += a[0] * b[1] - a[1] * b[0];
    }
    return 0.5 * sum;
}

double svam_polygons_area(const svam_polygons *p)
{
    size_t k;
    double sum = 0;
    for (k = 0; k < p->nloops; k++)
        sum += svam_polygon_area(p, k);
    return sum;
}

/* Key of the crossing of edge (lo, hi): lo below, hi at or above the plane. */
static key edge_key(const svam_mesh *m, int axis, double value, uint32_t below, uint32_t above,
                    uint32_t *below_out)
{
    key k;
    *below_out = below;
    if (m->V[3 * (size_t)above + axis] == value) {
        k.a = k.b = above;
    } else {
        k.a = below < above ? below : above;
        k.b = below < above ? above : below;
    }
    return k;
}

static svam_status check_input(svam_ctx *ctx, const svam_mesh *m, int axis, double value)
{
    size_t i;
    if (axis < 0 || axis > 2)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "section: axis %d is not 0, 1 or 2", axis);
    if (!isfinite(value))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "section: plane value is not finite");
    if (!m || (m->nt && (!m->T || !m->V)) || m->nv > UINT32_MAX)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "section: invalid mesh");
    for (i = 0; i < 3 * m->nt; i++)
        if (m->T[i] >= m->nv)
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "section: triangle %lu uses vertex %lu of %lu",
                              (unsigned long)(i / 3), (unsigned long)m->T[i],
                              (unsigned long)m->nv);
    for (i = 0; i < 3 * m->nv; i++)
        if (!isfinite(m->V[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "section: vertex %lu is not finite",
                              (unsigned long)(i / 3));
    return SVAM_OK;
}

/* Every cut triangle's segment, from its down-crossing to its up-crossing (going round
 * the triangle counter-clockwise from outside), which puts the material on the left. */
static svam_status collect_segments(svam_ctx *ctx, const svam_mesh *m, int axis, double value,
                                    svam__vec *segs)
{
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *tri = m->T + 3 * t;
        int up[3], i, iu = -1, id = -1;
        seg s;
        for (i = 0; i < 3; i++)
            up[i] = m->V[3 * (size_t)tri[i] + axis] >= value;
        if (up[0] == up[1] && up[1] == up[2])
            continue;
        for (i = 0; i < 3; i++) {
            if (!up[i] && up[(i + 1) % 3])
                iu = i;
            if (up[i] && !up[(i + 1) % 3])
                id = i;
        }
        s.from = edge_key(m, axis, value, tri[(id + 1) % 3], tri[id], &s.from_below);
        s.to = edge_key(m, axis, value, tri[iu], tri[(iu + 1) % 3], &s.to_below);
        if (!key_cmp(s.from, s.to))
            continue; /* both crossings at one on-plane vertex: no length */
        if (svam__vec_push(ctx, segs, &s, 1))
            return svam__nomem(ctx, "section segments");
    }
    return SVAM_OK;
}

static void key_point(const svam_mesh *m, int axis, double value, key k, uint32_t below,
                      double out[2])
{
    static const int U[3] = {1, 0, 0}, W[3] = {2, 2, 1};
    const double *a = m->V + 3 * (size_t)below, *b;
    double t;
    if (k.a == k.b) {
        b = m->V + 3 * (size_t)k.a;
        out[0] = b[U[axis]];
        out[1] = b[W[axis]];
        return;
    }
    b = m->V + 3 * (size_t)(k.a == below ? k.b : k.a);
    t = (value - a[axis]) / (b[axis] - a[axis]);
    out[0] = a[U[axis]] + t * (b[U[axis]] - a[U[axis]]);
    out[1] = a[W[axis]] + t * (b[W[axis]] - a[W[axis]]);
}

/* First unused segment starting at k (segments sorted by start key), or n. */
static size_t find_from(const seg *s, const unsigned char *used, size_t n, key k)
{
    size_t lo = 0, hi = n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (key_cmp(s[mid].from, k) < 0)
            lo = mid + 1;
        else
            hi = mid;
    }
    while (lo < n && !key_cmp(s[lo].from, k) && used[lo])
        lo++;
    return lo < n && !key_cmp(s[lo].from, k) ? lo : n;
}

typedef struct walk_out {
    svam__vec pts;    /* double[2] */
    svam__vec starts; /* size_t */
} walk_out;

static svam_status reverse_loop(walk_out *w, size_t first)
{
    double *p = (double *)w->pts.data;
    size_t i = first, j = w->pts.len - 1;
    while (i < j) {
        double t0 = p[2 * i], t1 = p[2 * i + 1];
        p[2 * i] = p[2 * j];
        p[2 * i + 1] = p[2 * j + 1];
        p[2 * j] = t0;
        p[2 * j + 1] = t1;
        i++;
        j--;
    }
    return SVAM_OK;
}

/* Follow segments from s[first] until the walk returns to its start key. */
static svam_status walk_loop(svam_ctx *ctx, const svam_mesh *m, int axis, double value,
                             const seg *s, unsigned char *used, size_t n, size_t first,
                             walk_out *w)
{
    size_t cur = first, loop_first = w->pts.len;
    key at;
    for (;;) {
        double p[2];
        used[cur] = 1;
        key_point(m, axis, value, s[cur].from, s[cur].from_below, p);
        if (svam__vec_push(ctx, &w->pts, p, 1))
            return svam__nomem(ctx, "section points");
        if (!key_cmp(s[cur].to, s[first].from))
            break;
        at = s[cur].to;
        cur = find_from(s, used, n, at);
        if (cur == n)
            return svam__fail(ctx, SVAM_E_BAD_MESH,
                              "section: the cut does not close at mesh %s %lu-%lu (the mesh "
                              "is open, not welded or not consistently oriented)",
                              at.a == at.b ? "vertex" : "edge", (unsigned long)at.a,
                              (unsigned long)at.b);
    }
    if (w->pts.len - loop_first < 3) {
        w->pts.len = loop_first; /* a two-point sliver: no area */
        return SVAM_OK;
    }
    if (axis == 1)
        reverse_loop(w, loop_first); /* (x, z) is seen from −y */
    if (svam__vec_push(ctx, &w->starts, &loop_first, 1))
        return svam__nomem(ctx, "section loops");
    return SVAM_OK;
}

static svam_status assemble(svam_ctx *ctx, const svam_mesh *m, int axis, double value,
                            seg *s, size_t n, svam_polygons *out)
{
    unsigned char *used = (unsigned char *)svam__calloc(ctx, n ? n : 1, 1);
    walk_out w;
    svam_status st = SVAM_OK;
    size_t i;
    svam__vec_init(&w.pts, 2 * sizeof(double));
    svam__vec_init(&w.starts, sizeof(size_t));
    if (!used)
        return svam__nomem(ctx, "section flags");
    if (n > 1)
        qsort(s, n, sizeof *s, seg_cmp);
    for (i = 0; i < n && !st; i++)
        if (!used[i])
            st = walk_loop(ctx, m, axis, value, s, used, n, i, &w);
    if (!st && w.starts.len && svam__vec_push(ctx, &w.starts, &w.pts.len, 1))
        st = svam__nomem(ctx, "section loops");
    svam__free(ctx, used);
    if (st) {
        svam__vec_free(ctx, &w.pts);
        svam__vec_free(ctx, &w.starts);
        return st;
    }
    out->np = w.pts.len;
    out->nloops = w.starts.len ? w.starts.len - 1 : 0;
    out->P = (double *)svam__vec_release(&w.pts);
    out->start = (size_t *)svam__vec_release(&w.starts);
    return SVAM_OK;
}

svam_status svam_render_section(svam_ctx *ctx, const svam_mesh *m, int axis, double value,
                                svam_polygons *out)
{
    svam__vec segs;
    svam_status st;
    if (!out)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "section: no output");
    memset(out, 0, sizeof *out);
    st = check_input(ctx, m, axis, value);
    if (st)
        return st;
    svam__vec_init(&segs, sizeof(seg));
    st = collect_segments(ctx, m, axis, value, &segs);
    if (!st)
        st = assemble(ctx, m, axis, value, (seg *)segs.data, segs.len, out);
    svam__vec_free(ctx, &segs);
    if (st)
        memset(out, 0, sizeof *out);
    return st;
}
