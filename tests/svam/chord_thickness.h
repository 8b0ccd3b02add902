/* tests/svam/chord_thickness.h — layer thickness measured on OUTPUT meshes only, without
 * the field or the library's thickness code: at random points inside the outline, the
 * shortest chord through the point across the material solid that holds it (the sum of
 * the distances to its surface along +d and −d, minimised over 128 directions d). For a
 * layer of thickness t the shortest chord is t (along the layer's normal); chords that
 * end on the outline's own faces are not layer chords and are left out. The ray casts
 * walk a uniform grid of the triangles (3D DDA). Percentiles are by count over uniform
 * points, i.e. by volume. */
#ifndef SVAM_TEST_CHORD_THICKNESS_H
#define SVAM_TEST_CHORD_THICKNESS_H

#include "harness.h"
#include "svam/svam.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct tri_grid {
    const svam_mesh *m;
    double lo[3], cell;
    int n[3];
    uint32_t *start; /* #cells + 1 */
    uint32_t *items;
    uint8_t *on_outline; /* #nt: the triangle lies in a face of the outline's box */
} tri_grid;

static inline int tg_clampi(int v, int lo, int hi) { return v < lo ? lo : v > hi ? hi : v; }

static inline int tg_cell_index(const tri_grid *g, double x, int k)
{
    return tg_clampi((int)floor((x - g->lo[k]) / g->cell), 0, g->n[k] - 1);
}

static inline void tg_tri_box(const svam_mesh *m, size_t t, double b[6])
{
    int i, k;
    for (k = 0; k < 3; k++)
        b[k] = HUGE_VAL, b[k + 3] = -HUGE_VAL;
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++) {
            double x = m->V[3 * m->T[3 * t + i] + k];
            b[k] = x < b[k] ? x : b[k];
            b[k + 3] = x > b[k + 3] ? x : b[k + 3];
        }
}

/* outline_box: triangles whose three vertices lie on one face of it are outline faces. */
static inline int tri_grid_build(tri_grid *g, const svam_mesh *m, const double outline_box[6])
{
    double b[6], ext = 0, tol;
    size_t t, ncell, pass;
    int k;
    memset(g, 0, sizeof *g);
    g->m = m;
    svam_mesh_bbox(m, b);
    for (k = 0; k < 3; k++)
        ext = b[k + 3] - b[k] > ext ? b[k + 3] - b[k] : ext;
    g->cell = ext / 96.0;
    if (!(g->cell > 0))
        return 0;
    for (k = 0; k < 3; k++) {
        g->lo[k] = b[k];
        g->n[k] = (int)ceil((b[k + 3] - b[k]) / g->cell) + 1;
    }
    ncell = (size_t)g->n[0] * g->n[1] * g->n[2];
    g->start = (uint32_t *)calloc(ncell + 1, sizeof(uint32_t));
    g->on_outline = (uint8_t *)calloc(m->nt ? m->nt : 1, 1);
    if (!g->start || !g->on_outline)
        return 0;
    tol = 1e-6 * ext;
    for (t = 0; t < m->nt; t++)
        for (k = 0; k < 6; k++) {
            int i, all = 1;
            for (i = 0; i < 3; i++)
                all &= fabs(m->V[3 * m->T[3 * t + i] + k % 3] - outline_box[k]) <= tol;
            g->on_outline[t] |= (uint8_t)all;
        }
    for (pass = 0; pass < 2; pass++) { /* count, then fill */
        for (t = 0; t < m->nt; t++) {
            int i0[3], i1[3], x, y, z;
            tg_tri_box(m, t, b);
            for (k = 0; k < 3; k++)
                i0[k] = tg_cell_index(g, b[k], k), i1[k] = tg_cell_index(g, b[k + 3], k);
            for (z = i0[2]; z <= i1[2]; z++)
                for (y = i0[1]; y <= i1[1]; y++)
                    for (x = i0[0]; x <= i1[0]; x++) {
                        size_t c = ((size_t)z * g->n[1] + y) * g->n[0] + x;
                        if (pass == 0)
                            g->start[c + 1]++;
                        else
                            g->items[g->start[c]++] = (uint32_t)t;
                    }
        }
        if (pass == 0) {
            for (t = 0; t < ncell; t++)
                g->start[t + 1] += g->start[t];
            g->items = (uint32_t *)malloc((g->start[ncell] ? g->start[ncell] : 1) * sizeof(uint32_t));
            if (!g->items)
                return 0;
        } else { /* starts were advanced to the ends: shift back */
            for (t = ncell; t > 0; t--)
                g->start[t] = g->start[t - 1];
            g->start[0] = 0;
        }
    }
    return 1;
}

static inline void tri_grid_free(tri_grid *g)
{
    free(g->start), free(g->items), free(g->on_outline);
    memset(g, 0, sizeof *g);
}

/* Möller–Trumbore: the ray parameter of the hit, or HUGE_VAL. */
static inline double tg_hit(const svam_mesh *m, size_t t, const double o[3], const double d[3])
{
    const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                 *c = m->V + 3 * m->T[3 * t + 2];
    double e1[3], e2[3], p[3], q[3], s[3], det, u, v, tt;
    int k;
    for (k = 0; k < 3; k++)
        e1[k] = b[k] - a[k], e2[k] = c[k] - a[k], s[k] = o[k] - a[k];
    p[0] = d[1] * e2[2] - d[2] * e2[1], p[1] = d[2] * e2[0] - d[0] * e2[2],
    p[2] = d[0] * e2[1] - d[1] * e2[0];
    det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
    if (det == 0)
        return HUGE_VAL;
    u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) / det;
    if (u < 0 || u > 1)
        return HUGE_VAL;
    q[0] = s[1] * e1[2] - s[2] * e1[1], q[1] = s[2] * e1[0] - s[0] * e1[2],
    q[2] = s[0] * e1[1] - s[1] * e1[0];
    v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
    if (v < 0 || u + v > 1)
        return HUGE_VAL;
    tt = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det;
    return tt > 0 ? tt : HUGE_VAL;
}

/* Nearest hit along o + t·d (|d| = 1): *tri gets the triangle (SIZE_MAX: none). */
static inline double tri_grid_cast(const tri_grid *g, const double o[3], const double d[3],
                                   size_t *tri)
{
    int c[3], step[3], k;
    double tmax[3], tdelta[3], best = HUGE_VAL;
    *tri = (size_t)-1;
    for (k = 0; k < 3; k++) {
        c[k] = tg_cell_index(g, o[k], k);
        step[k] = d[k] > 0 ? 1 : -1;
        tdelta[k] = d[k] != 0 ? g->cell / fabs(d[k]) : HUGE_VAL;
        tmax[k] = d[k] != 0 ? ((g->lo[k] + (c[k] + (d[k] > 0)) * g->cell) - o[k]) / d[k]
                            : HUGE_VAL;
    }
    for (;;) {
        size_t cell = ((size_t)c[2] * g->n[1] + c[1]) * g->n[0] + c[0], i;
        double texit;
        for (i = g->start[cell]; i < g->start[cell + 1]; i++) {
            double t = tg_hit(g->m, g->items[i], o, d);
            if (t < best)
                best = t, *tri = g->items[i];
        }
        k = tmax[0] < tmax[1] ? (tmax[0] < tmax[2] ? 0 : 2) : (tmax[1] < tmax[2] ? 1 : 2);
        texit = tmax[k];
        if (best <= texit)
            return best;
        c[k] += step[k];
        if (c[k] < 0 || c[k] >= g->n[k])
            return best;
        tmax[k] += tdelta[k];
    }
}

/* 1 if o is inside the solid: the first surface hit along a few fixed directions is
 * reached from behind (the outward normal points along the ray), by majority. */
static inline int tri_grid_inside(const tri_grid *g, const double o[3])
{
    static const double dirs[3][3] = {{0.5773502691896258, 0.5773502691896258, 0.5773502691896258},
                                      {-0.26726124191242440, 0.53452248382484879, -0.80178372573727319},
                                      {0.87287156094396956, -0.43643578047198478, -0.21821789023599239}};
    int i, votes = 0;
    for (i = 0; i < 3; i++) {
        size_t t;
        const svam_mesh *m = g->m;
        if (tri_grid_cast(g, o, dirs[i], &t) < HUGE_VAL) {
            const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                         *c = m->V + 3 * m->T[3 * t + 2];
            double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
            double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                           e1[0] * e2[1] - e1[1] * e2[0]};
            votes += n[0] * dirs[i][0] + n[1] * dirs[i][1] + n[2] * dirs[i][2] > 0;
        }
    }
    return votes >= 2;
}

#define CHORD_DIRECTIONS 128

/* Shortest layer chord through o inside g's solid; -1 when every chord ends on the
 * outline. */
static inline double tri_grid_min_chord(const tri_grid *g, const double o[3])
{
    double best = HUGE_VAL;
    int i;
    for (i = 0; i < CHORD_DIRECTIONS; i++) { /* a Fibonacci spiral over the half sphere */
        double z = 1.0 - (i + 0.5) / CHORD_DIRECTIONS, r = sqrt(1 - z * z);
        double phi = i * 2.399963229728653, d[3], back[3], a, b;
        size_t ta, tb;
        d[0] = r * cos(phi), d[1] = r * sin(phi), d[2] = z;
        back[0] = -d[0], back[1] = -d[1], back[2] = -d[2];
        a = tri_grid_cast(g, o, d, &ta);
        b = tri_grid_cast(g, o, back, &tb);
        if (ta == (size_t)-1 || tb == (size_t)-1 || g->on_outline[ta] || g->on_outline[tb])
            continue;
        if (a + b < best)
            best = a + b;
    }
    return best < HUGE_VAL ? best : -1;
}

static int chord_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

typedef struct chord_stats {
    double p1, p5, p50, p95;
    size_t samples;
} chord_stats;

/* Sample npoints uniform points of the box outline (deterministic; on the plane
 * z = *plane_z when plane_z is not NULL), measure each that falls in material k;
 * stats[k] by count. */
static inline int chord_measure_in(const svam_mesh mat[2], const double obox[6], int npoints,
                                   const double *plane_z, chord_stats stats[2])
{
    tri_grid g[2];
    double *th[2];
    size_t n[2] = {0, 0};
    uint64_t seed = 0x9E3779B97F4A7C15ull;
    int i, k;
    memset(stats, 0, 2 * sizeof *stats);
    th[0] = (double *)malloc((size_t)npoints * sizeof(double));
    th[1] = (double *)malloc((size_t)npoints * sizeof(double));
    if (!th[0] || !th[1] || !tri_grid_build(&g[0], &mat[0], obox) ||
        !tri_grid_build(&g[1], &mat[1], obox))
        return 0;
    for (i = 0; i < npoints; i++) {
        double p[3];
        for (k = 0; k < 3; k++) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            p[k] = obox[k] + (obox[k + 3] - obox[k]) * ((double)(seed >> 11) / 9007199254740992.0);
        }
        if (plane_z)
            p[2] = *plane_z;
        for (k = 0; k < 2; k++)
            if (tri_grid_inside(&g[k], p)) {
                double t = tri_grid_min_chord(&g[k], p);
                if (t > 0)
                    th[k][n[k]++] = t;
                break;
            }
    }
    for (k = 0; k < 2; k++) {
        qsort(th[k], n[k], sizeof(double), chord_cmp);
        stats[k].samples = n[k];
        if (n[k]) {
            stats[k].p1 = th[k][(size_t)(0.01 * (n[k] - 1))];
            stats[k].p5 = th[k][(size_t)(0.05 * (n[k] - 1))];
            stats[k].p50 = th[k][(size_t)(0.50 * (n[k] - 1))];
            stats[k].p95 = th[k][(size_t)(0.95 * (n[k] - 1))];
        }
        free(th[k]);
        tri_grid_free(&g[k]);
    }
    return 1;
}

static inline int chord_measure(const svam_mesh mat[2], const double obox[6], int npoints,
                                chord_stats stats[2])
{
    return chord_measure_in(mat, obox, npoints, NULL, stats);
}

#endif
