/* render/bands.c — the layer index of each band of a SVAM section (svam_render_layer_index):
 * regions of each material's section, their neighbours across the interfaces (points
 * both sections share exactly), and a breadth-first walk out from the regions that touch
 * a component. Based on: even-odd point-in-polygon by ray crossing; BFS. */
#include "svam/render.h"
#include "core/internal.h"
#include <math.h>
#include <stdlib.h>

/* A point of a loop of one of the two materials, for the exact shared-point match. */
typedef struct ptref {
    double u, v;
    uint32_t region; /* global region id: material 1's first, then material 2's */
    uint32_t loop;   /* global loop id, the same way */
} ptref;

static int ptref_cmp(const void *pa, const void *pb)
{
    const ptref *a = (const ptref *)pa, *b = (const ptref *)pb;
    if (a->u != b->u)
        return a->u < b->u ? -1 : 1;
    if (a->v != b->v)
        return a->v < b->v ? -1 : 1;
    return a->region < b->region ? -1 : a->region > b->region;
}

/* How two neighbouring regions (r1 of material 1, r2 of material 2) meet. */
enum { SIDE = 0, INSIDE_1 = 1 /* r2 lies in a hole of r1 */, INSIDE_2 = 2 /* r1 in r2 */ };

static int pair_cmp(const void *pa, const void *pb)
{
    const uint32_t *a = (const uint32_t *)pa, *b = (const uint32_t *)pb;
    if (a[0] != b[0])
        return a[0] < b[0] ? -1 : 1;
    return a[1] < b[1] ? -1 : a[1] > b[1];
}

/* 1 when (u, v) is inside loop k (even-odd crossing of a ray towards +u). */
static int in_loop(const svam_polygons *p, size_t k, double u, double v)
{
    size_t i, s = p->start[k], n = p->start[k + 1] - s;
    int in = 0;
    for (i = 0; i < n; i++) {
        const double *a = p->P + 2 * (s + i), *b = p->P + 2 * (s + (i + 1) % n);
        if ((a[1] > v) != (b[1] > v) && u < a[0] + (v - a[1]) * (b[0] - a[0]) / (b[1] - a[1]))
            in = !in;
    }
    return in;
}

/* region[k] = the outer loop of loop k's region, offset by base: an outer loop is its
 * own; a hole belongs to the smallest outer loop that contains its first point. */
static void regions(const svam_polygons *p, uint32_t base, uint32_t *region)
{
    size_t k, j;
    for (k = 0; k < p->nloops; k++) {
        double best = HUGE_VAL;
        region[k] = base + (uint32_t)k;
        if (svam_polygon_area(p, k) > 0)
            continue;
        for (j = 0; j < p->nloops; j++) {
            double a = svam_polygon_area(p, j);
            const double *q = p->P + 2 * p->start[k];
            if (a > 0 && a < best && in_loop(p, j, q[0], q[1]))
                best = a, region[k] = base + (uint32_t)j;
        }
    }
}

/* Distance from (u, v) to the segment a b. */
static double seg_dist(const double *a, const double *b, double u, double v)
{
    double dx = b[0] - a[0], dy = b[1] - a[1], l2 = dx * dx + dy * dy, t = 0;
    if (l2 > 0) {
        t = ((u - a[0]) * dx + (v - a[1]) * dy) / l2;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
    }
    dx = a[0] + t * dx - u, dy = a[1] + t * dy - v;
    return sqrt(dx * dx + dy * dy);
}

/* Mark layer 0: the material-1 region nearest to the first point of each component loop,
 * when it passes within eps. */
static void roots(const svam_polygons *m1, const uint32_t *region, const svam_polygons *comp,
                  size_t ncomp, double eps, int32_t *depth)
{
    size_t c, k, i;
    for (c = 0; c < ncomp; c++)
        for (k = 0; k < comp[c].nloops; k++) {
            const double *q = comp[c].P + 2 * comp[c].start[k];
            double best = HUGE_VAL;
            size_t at = 0, l;
            for (l = 0; l < m1->nloops; l++) {
                size_t s = m1->start[l], n = m1->start[l + 1] - s;
                for (i = 0; i < n; i++) {
                    double d = seg_dist(m1->P + 2 * (s + i), m1->P + 2 * (s + (i + 1) % n), q[0], q[1]);
                    if (d < best)
                        best = d, at = l;
                }
            }
            if (best <= eps)
                depth[region[at]] = 0;
        }
}

svam_status svam_render_layer_index(svam_ctx *ctx, const svam_polygons *m1,
                                    const svam_polygons *m2, const svam_polygons *comp,
                                    size_t ncomp, double eps, int max_index, int32_t *idx1,
                                    int32_t *idx2)
{
    size_t nl = m1->nloops + m2->nloops, np = m1->np + m2->np, i, j, k, ne = 0, head = 0, tail = 0;
    uint32_t *region = (uint32_t *)svam__malloc_array(ctx, nl ? nl : 1, sizeof *region);
    int32_t *depth = (int32_t *)svam__malloc_array(ctx, nl ? nl : 1, sizeof *depth);
    ptref *pts = (ptref *)svam__malloc_array(ctx, np ? np : 1, sizeof *pts);
    uint32_t *edges = (uint32_t *)svam__malloc_array(ctx, np ? np : 1, 3 * sizeof *edges);
    uint32_t *queue = (uint32_t *)svam__malloc_array(ctx, nl ? nl : 1, sizeof *queue);
    uint8_t *shared = (uint8_t *)svam__calloc(ctx, nl ? nl : 1, 1);
    svam_status st = SVAM_OK;
    if (!region || !depth || !pts || !edges || !queue || !shared) {
        st = svam__nomem(ctx, "layer index");
        goto done;
    }
    regions(m1, 0, region);
    regions(m2, (uint32_t)m1->nloops, region + m1->nloops);
    for (i = 0; i < nl; i++)
        depth[i] = -1;
    roots(m1, region, comp, ncomp, eps, depth);
    for (k = 0, j = 0; k < 2; k++) { /* every loop point with its region */
        const svam_polygons *p = k ? m2 : m1;
        size_t l;
        for (l = 0; l < p->nloops; l++)
            for (i = p->start[l]; i < p->start[l + 1]; i++, j++) {
                pts[j].u = p->P[2 * i], pts[j].v = p->P[2 * i + 1];
                pts[j].region = region[(k ? m1->nloops : 0) + l];
                pts[j].loop = (uint32_t)((k ? m1->nloops : 0) + l);
            }
    }
    qsort(pts, np, sizeof *pts, ptref_cmp);
    for (i = 0; i < np; i = j) { /* a point of both materials joins its regions */
        for (j = i + 1; j < np && pts[j].u == pts[i].u && pts[j].v == pts[i].v; j++)
            ;
        if (pts[i].region < m1->nloops && pts[j - 1].region >= m1->nloops) {
            /* how they meet: a hole of one around the outer loop of the other, or side
             * by side (two outer loops: bands cut by the outline) */
            int hole1 = svam_polygon_area(m1, pts[i].loop) < 0;
            int hole2 = svam_polygon_area(m2, pts[j - 1].loop - m1->nloops) < 0;
            edges[3 * ne] = pts[i].region, edges[3 * ne + 1] = pts[j - 1].region;
            edges[3 * ne + 2] = hole1 && !hole2 ? INSIDE_1 : hole2 && !hole1 ? INSIDE_2 : SIDE;
            ne++;
            for (k = i; k < j; k++)
                shared[pts[k].loop] = 1;
        }
    }
    for (k = 0; k < m1->nloops; k++) /* a hole of material 1 that no interface bounds */
        if (!shared[k] && svam_polygon_area(m1, k) < 0)
            depth[region[k]] = 0;
    qsort(edges, ne, 3 * sizeof *edges, pair_cmp);
    for (i = 0, j = 0; i < ne; i++) /* each pair of neighbours once (the first relation) */
        if (!j || edges[3 * i] != edges[3 * (j - 1)] || edges[3 * i + 1] != edges[3 * (j - 1) + 1]) {
            memcpy(edges + 3 * j, edges + 3 * i, 3 * sizeof *edges);
            j++;
        }
    ne = j;
    for (i = 0; i < nl; i++)
        if (depth[i] == 0)
            queue[tail++] = (uint32_t)i;
    /* BFS over the (few) pairs of neighbouring regions: one more outward (into the
     * region around), one less inward (into a region in a hole: the bands around a
     * component this plane passes above, reached from outside). Side by side (bands cut
     * by the outline) says no direction: those steps come only when no other is left,
     * one more unless that passes max_index. */
    for (;;) {
        size_t before = tail;
        while (head < tail) {
            uint32_t r = queue[head++];
            for (i = 0; i < ne; i++) {
                const uint32_t *e = edges + 3 * i;
                uint32_t o = e[0] == r ? e[1] : e[1] == r ? e[0] : r;
                int in = (e[0] == r && e[2] == INSIDE_1) || (e[1] == r && e[2] == INSIDE_2);
                if (o != r && depth[o] < 0 && e[2] != SIDE && (!in || depth[r] > 0)) {
                    depth[o] = depth[r] + (in ? -1 : 1);
                    queue[tail++] = o;
                }
            }
        }
        for (i = 0; i < ne; i++) { /* one round of side steps from every known region */
            const uint32_t *e = edges + 3 * i;
            int k0 = depth[e[0]] >= 0, k1 = depth[e[1]] >= 0;
            if (e[2] == SIDE && k0 != k1) {
                uint32_t r = k0 ? e[0] : e[1], o = k0 ? e[1] : e[0];
                int d = depth[r] + 1;
                if (max_index >= 0 && d > max_index)
                    d = depth[r] - 1;
                if (d >= 0) {
                    depth[o] = d;
                    queue[tail++] = o;
                }
            }
        }
        if (tail == before)
            break;
    }
    for (i = 0; i < m1->nloops; i++)
        idx1[i] = depth[region[i]];
    for (i = 0; i < m2->nloops; i++)
        idx2[i] = depth[region[m1->nloops + i]];
done:
    svam__free(ctx, region);
    svam__free(ctx, depth);
    svam__free(ctx, pts);
    svam__free(ctx, edges);
    svam__free(ctx, queue);
    svam__free(ctx, shared);
    return st;
}
