/* tests/svam/section_compare.c — raster and boundary-distance comparison of the plane
 * sections of two designs (see section_compare.h).
 * Based on: scanline polygon fill with the even-odd rule and half-open crossings
 * (J. D. Foley et al., "Computer Graphics: Principles and Practice", 2nd ed., §3.6). */
#include "section_compare.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct raster {
    double u0, v0, step;
    int w, h;
    unsigned char *cell; /* #w×h: 0 none, 1 material 1, 2 material 2 */
} raster;

static void box_of(const svam_polygons *p, double box[4])
{
    size_t i;
    for (i = 0; i < p->np; i++) {
        double u = p->P[2 * i], v = p->P[2 * i + 1];
        box[0] = u < box[0] ? u : box[0];
        box[1] = v < box[1] ? v : box[1];
        box[2] = u > box[2] ? u : box[2];
        box[3] = v > box[3] ? v : box[3];
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Paint the cells whose centres the polygons enclose (even-odd) with value. */
static int fill(raster *r, const svam_polygons *p, unsigned char value)
{
    double *xs = (double *)malloc((p->np ? p->np : 1) * sizeof *xs);
    int row;
    if (!xs)
        return 1;
    for (row = 0; row < r->h; row++) {
        double v = r->v0 + (row + 0.5) * r->step;
        size_t k, n = 0, i;
        for (k = 0; k < p->nloops; k++)
            for (i = p->start[k]; i < p->start[k + 1]; i++) {
                size_t j = i + 1 < p->start[k + 1] ? i + 1 : p->start[k];
                double va = p->P[2 * i + 1], vb = p->P[2 * j + 1];
                if ((va <= v) != (vb <= v)) {
                    double s = (v - va) / (vb - va);
                    xs[n++] = p->P[2 * i] + s * (p->P[2 * j] - p->P[2 * i]);
                }
            }
        qsort(xs, n, sizeof *xs, cmp_double);
        for (i = 0; i + 1 < n; i += 2) {
            int c0 = (int)ceil((xs[i] - r->u0) / r->step - 0.5);
            int c1 = (int)floor((xs[i + 1] - r->u0) / r->step - 0.5);
            int c;
            for (c = c0 < 0 ? 0 : c0; c <= c1 && c < r->w; c++)
                r->cell[(size_t)row * r->w + c] = value;
        }
    }
    free(xs);
    return 0;
}

static double point_segment_distance(double pu, double pv, const double *a, const double *b)
{
    double du = b[0] - a[0], dv = b[1] - a[1], len2 = du * du + dv * dv, s = 0, eu, ev;
    if (len2 > 0)
        s = ((pu - a[0]) * du + (pv - a[1]) * dv) / len2;
    s = s < 0 ? 0 : s > 1 ? 1 : s;
    eu = a[0] + s * du - pu, ev = a[1] + s * dv - pv;
    return sqrt(eu * eu + ev * ev);
}

/* Distance from every point of pa to the nearest segment of pb, through a grid of
 * pb's segments with cells of `cell` (the search widens ring by ring). */
static int boundary_shifts(const svam_polygons *pa, const svam_polygons *pb, const double box[4],
                           double cell, double *dist)
{
    int gw = (int)((box[2] - box[0]) / cell) + 1, gh = (int)((box[3] - box[1]) / cell) + 1;
    size_t ncell = (size_t)gw * gh, k, i, *off = (size_t *)calloc(ncell + 1, sizeof(size_t));
    size_t *seg = NULL;
    int pass;
    if (!off)
        return 1;
    for (pass = 0; pass < 2; pass++) { /* count, then place each segment in its cells */
        for (k = 0; k < pb->nloops; k++)
            for (i = pb->start[k]; i < pb->start[k + 1]; i++) {
                size_t j = i + 1 < pb->start[k + 1] ? i + 1 : pb->start[k];
                int x0 = (int)((fmin(pb->P[2 * i], pb->P[2 * j]) - box[0]) / cell);
                int x1 = (int)((fmax(pb->P[2 * i], pb->P[2 * j]) - box[0]) / cell);
                int y0 = (int)((fmin(pb->P[2 * i + 1], pb->P[2 * j + 1]) - box[1]) / cell);
                int y1 = (int)((fmax(pb->P[2 * i + 1], pb->P[2 * j + 1]) - box[1]) / cell);
                int x, y;
                for (y = y0; y <= y1; y++)
                    for (x = x0; x <= x1; x++) {
                        size_t c = (size_t)y * gw + x;
                        if (pass == 0)
                            off[c + 1]++;
                        else
                            seg[off[c]++] = i;
                    }
            }
        if (pass == 0) {
            for (k = 0; k < ncell; k++)
                off[k + 1] += off[k];
            seg = (size_t *)malloc((off[ncell] ? off[ncell] : 1) * sizeof *seg);
            if (!seg) {
                free(off);
                return 1;
            }
        } else {
            for (k = ncell; k > 0; k--)
                off[k] = off[k - 1];
            off[0] = 0;
        }
    }
    for (i = 0; i < pa->np; i++) {
        double pu = pa->P[2 * i], pv = pa->P[2 * i + 1], best = HUGE_VAL;
        int cx = (int)((pu - box[0]) / cell), cy = (int)((pv - box[1]) / cell), ring;
        for (ring = 0; ring < gw + gh && !(best <= (ring - 1) * cell); ring++) {
            int x, y;
            for (y = cy - ring; y <= cy + ring; y++)
                for (x = cx - ring; x <= cx + ring; x++) {
                    size_t c, s;
                    if (x < 0 || y < 0 || x >= gw || y >= gh ||
                        (abs(x - cx) != ring && abs(y - cy) != ring))
                        continue;
                    c = (size_t)y * gw + x;
                    for (s = off[c]; s < off[c + 1]; s++) {
                        size_t a = seg[s], loop = 0, b;
                        while (pb->start[loop + 1] <= a)
                            loop++;
                        b = a + 1 < pb->start[loop + 1] ? a + 1 : pb->start[loop];
                        best = fmin(best, point_segment_distance(pu, pv, pb->P + 2 * a,
                                                                 pb->P + 2 * b));
                    }
                }
        }
        dist[i] = best;
    }
    free(off);
    free(seg);
    return 0;
}

int section_compare(const svam_mesh a[2], const svam_mesh b[2], int axis, double value,
                    int cells, section_difference *out)
{
    svam_ctx ctx;
    svam_polygons pa[2], pb[2];
    double box[4] = {HUGE_VAL, HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, *dist = NULL;
    raster ra, rb;
    int k, bad = 0;
    size_t i, differ = 0;
    svam_ctx_init(&ctx);
    memset(out, 0, sizeof *out);
    memset(pa, 0, sizeof pa);
    memset(pb, 0, sizeof pb);
    for (k = 0; k < 2 && !bad; k++)
        bad = svam_render_section(&ctx, &a[k], axis, value, &pa[k]) ||
              svam_render_section(&ctx, &b[k], axis, value, &pb[k]);
    for (k = 0; k < 2 && !bad; k++) {
        box_of(&pa[k], box);
        box_of(&pb[k], box);
    }
    if (!bad && !(box[2] > box[0] && box[3] > box[1]))
        bad = 1;
    if (!bad) {
        double side = fmax(box[2] - box[0], box[3] - box[1]);
        ra.step = rb.step = side / cells;
        ra.u0 = rb.u0 = box[0], ra.v0 = rb.v0 = box[1];
        ra.w = rb.w = (int)ceil((box[2] - box[0]) / ra.step);
        ra.h = rb.h = (int)ceil((box[3] - box[1]) / ra.step);
        ra.cell = (unsigned char *)calloc((size_t)ra.w * ra.h, 1);
        rb.cell = (unsigned char *)calloc((size_t)ra.w * ra.h, 1);
        dist = (double *)malloc((pa[0].np ? pa[0].np : 1) * sizeof *dist);
        bad = !ra.cell || !rb.cell || !dist;
        for (k = 0; k < 2 && !bad; k++)
            bad = fill(&ra, &pa[k], (unsigned char)(k + 1)) || fill(&rb, &pb[k], (unsigned char)(k + 1));
        if (!bad) {
            for (i = 0; i < (size_t)ra.w * ra.h; i++) {
                if (ra.cell[i] || rb.cell[i])
                    out->pixels++;
                differ += ra.cell[i] != rb.cell[i];
            }
            out->disagreement = out->pixels ? (double)differ / out->pixels : 0;
            bad = boundary_shifts(&pa[0], &pb[0], box, 4 * ra.step, dist);
        }
        if (!bad && pa[0].np) {
            qsort(dist, pa[0].np, sizeof *dist, cmp_double);
            out->max_shift = dist[pa[0].np - 1];
            out->p99_shift = dist[(size_t)(0.99 * (pa[0].np - 1))];
        }
        free(ra.cell);
        free(rb.cell);
        free(dist);
    }
    for (k = 0; k < 2; k++) {
        svam_polygons_free(&ctx, &pa[k]);
        svam_polygons_free(&ctx, &pb[k]);
    }
    return bad;
}
