/* bench/voronoi_clean_bench.c — the demo circuit's Voronoi interface complex before and
 * after svam_cells_clean: edge statistics, cleaning time, and TetGen's CPU time on the
 * pipeline's PLC (complex + components, quality 1.6, max volume (side/12)^3/8.485).
 * Based on: src/svam/pipeline.c build_plc. (voronoi_clean_bench [--no-tetgen] [--no-before] [--components-only]
 * [--min-edge F: delta = F h] [--no-decimate]) */
#define _XOPEN_SOURCE 700
#include "svam/svam.h"
#include "svam/voronoi.h"
#include "svam/tet.h"
#include "svam/mesh.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

static double cpu_seconds(void)
{
    struct rusage self, kids;
    getrusage(RUSAGE_SELF, &self);
    getrusage(RUSAGE_CHILDREN, &kids);
    return (double)(self.ru_utime.tv_sec + self.ru_stime.tv_sec + kids.ru_utime.tv_sec +
                    kids.ru_stime.tv_sec) +
           1e-6 * (double)(self.ru_utime.tv_usec + self.ru_stime.tv_usec + kids.ru_utime.tv_usec +
                           kids.ru_stime.tv_usec);
}

static double peak_rss_mb(void)
{
    struct rusage self, kids;
    getrusage(RUSAGE_SELF, &self);
    getrusage(RUSAGE_CHILDREN, &kids);
    return (double)(self.ru_maxrss > kids.ru_maxrss ? self.ru_maxrss : kids.ru_maxrss) / 1024.0;
}

/* A point just inside the largest triangle of a closed outward mesh (for TetGen's hole). */
static void inner_point(const svam_mesh *m, double out[3])
{
    size_t t, best = 0;
    double ba = -1, n[3] = {0, 0, 0}, l;
    int k;
    for (t = 0; t < m->nt; t++) {
        const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                     *c = m->V + 3 * m->T[3 * t + 2];
        double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        double x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
        if (x * x + y * y + z * z > ba)
            ba = x * x + y * y + z * z, best = t, n[0] = x, n[1] = y, n[2] = z;
    }
    l = sqrt(ba);
    for (k = 0; k < 3; k++) {
        const double *a = m->V + 3 * m->T[3 * best], *b = m->V + 3 * m->T[3 * best + 1],
                     *c = m->V + 3 * m->T[3 * best + 2];
        out[k] = (a[k] + b[k] + c[k]) / 3.0 - 1e-3 * sqrt(l) * n[k] / l;
    }
}

/* Smallest angle of every complex triangle: how many are below 1, 5, 10, 20 degrees. */
static void angle_stats(const svam_cells *cl, const char *what)
{
    size_t t, cnt[4] = {0, 0, 0, 0};
    static const double lim[4] = {1, 5, 10, 20};
    for (t = 0; t < cl->nt; t++) {
        double mn = 180;
        int k, j;
        for (k = 0; k < 3; k++) {
            const double *p = cl->V + 3 * cl->T[3 * t + k], *q = cl->V + 3 * cl->T[3 * t + (k + 1) % 3],
                         *r = cl->V + 3 * cl->T[3 * t + (k + 2) % 3];
            double u[3], v[3], d = 0, lu = 0, lv = 0, a;
            for (j = 0; j < 3; j++)
                u[j] = q[j] - p[j], v[j] = r[j] - p[j], d += u[j] * v[j], lu += u[j] * u[j], lv += v[j] * v[j];
            a = acos(d / sqrt(lu * lv)) * 180 / 3.14159265358979;
            mn = a < mn ? a : mn;
        }
        for (k = 0; k < 4; k++)
            cnt[k] += mn < lim[k];
    }
    printf("{\"bench\": \"clean_angles_%s\", \"size\": %lu, \"below_1deg\": %lu, \"below_5deg\": %lu, "
           "\"below_10deg\": %lu, \"below_20deg\": %lu}\n", what, (unsigned long)cl->nt,
           (unsigned long)cnt[0], (unsigned long)cnt[1], (unsigned long)cnt[2], (unsigned long)cnt[3]);
}

typedef struct ekey {
    uint64_t key;
    uint32_t apex;
} ekey;

static int cmp_ekey(const void *x, const void *y)
{
    const ekey *a = (const ekey *)x, *b = (const ekey *)y;
    return a->key < b->key ? -1 : a->key > b->key ? 1 : (a->apex < b->apex ? -1 : a->apex > b->apex);
}

/* Smallest angle between two facets of the complex around each edge (the dihedral
 * wedges TetGen must resolve): how many edges are below 5, 10, 20, 30 degrees. */
static void wedge_stats(const svam_cells *cl, const char *what)
{
    size_t n = 3 * cl->nt, i, j, cnt[4] = {0, 0, 0, 0}, cntb[4] = {0, 0, 0, 0};
    static const double lim[4] = {5, 10, 20, 30};
    ekey *e = (ekey *)malloc(n * sizeof *e);
    size_t t;
    int k;
    for (t = 0; t < cl->nt; t++)
        for (k = 0; k < 3; k++) {
            uint32_t u = cl->T[3 * t + k], v = cl->T[3 * t + (k + 1) % 3];
            e[3 * t + k].key = u < v ? ((uint64_t)u << 32 | v) : ((uint64_t)v << 32 | u);
            e[3 * t + k].apex = cl->T[3 * t + (k + 2) % 3];
        }
    qsort(e, n, sizeof *e, cmp_ekey);
    for (i = 0; i < n; i = j) {
        double mn = 180, w[16][3];
        uint32_t u, v;
        size_t m, a, b;
        int onbox;
        const double *pu, *pv;
        double d[3], dl;
        for (j = i; j < n && e[j].key == e[i].key; j++)
            ;
        u = (uint32_t)(e[i].key >> 32), v = (uint32_t)e[i].key;
        pu = cl->V + 3 * (size_t)u, pv = cl->V + 3 * (size_t)v;
        d[0] = pv[0] - pu[0], d[1] = pv[1] - pu[1], d[2] = pv[2] - pu[2];
        dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (k = 0; k < 3; k++)
            d[k] /= dl;
        for (m = 0; m < j - i && m < 16; m++) {
            const double *pa = cl->V + 3 * (size_t)e[i + m].apex;
            double x[3], pr, l;
            for (k = 0; k < 3; k++)
                x[k] = pa[k] - pu[k];
            pr = x[0] * d[0] + x[1] * d[1] + x[2] * d[2];
            for (k = 0; k < 3; k++)
                x[k] -= pr * d[k];
            l = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
            for (k = 0; k < 3; k++)
                w[m][k] = x[k] / l;
        }
        for (a = 0; a < m; a++)
            for (b = a + 1; b < m; b++) {
                double c = w[a][0] * w[b][0] + w[a][1] * w[b][1] + w[a][2] * w[b][2];
                double ang = acos(c > 1 ? 1 : c < -1 ? -1 : c) * 180 / 3.14159265358979;
                mn = ang < mn ? ang : mn;
            }
        onbox = 0;
        for (k = 0; k < 6; k++)
            onbox |= pu[k % 3] == cl->box[k] && pv[k % 3] == cl->box[k];
        for (k = 0; k < 4; k++) {
            cnt[k] += mn < lim[k];
            cntb[k] += mn < lim[k] && onbox;
        }
    }
    printf("{\"bench\": \"clean_wedges_%s\", \"below_5deg\": %lu, \"below_10deg\": %lu, "
           "\"below_20deg\": %lu, \"below_30deg\": %lu, \"on_box_below_10\": %lu, \"on_box_below_30\": %lu}\n", what,
           (unsigned long)cnt[0], (unsigned long)cnt[1], (unsigned long)cnt[2], (unsigned long)cnt[3],
           (unsigned long)cntb[1], (unsigned long)cntb[3]);
    free(e);
}

static int mesh_plc(svam_ctx *ctx, const svam_cells *cells, const svam_mesh *comps, size_t n,
                    double quality, const char *what)
{
    size_t nv = cells->nv, nt = cells->nt, c, t, vo, to;
    double *V, *holes, t0, side;
    uint32_t *T;
    int32_t *mk;
    svam_plc plc;
    svam_tet_options o;
    svam_tetmesh tm;
    svam_status st;
    for (c = 0; c < n; c++)
        nv += comps[c].nv, nt += comps[c].nt;
    V = (double *)malloc(3 * nv * sizeof *V);
    T = (uint32_t *)malloc(3 * nt * sizeof *T);
    mk = (int32_t *)malloc(nt * sizeof *mk);
    holes = (double *)malloc(3 * n * sizeof *holes);
    memcpy(V, cells->V, 3 * cells->nv * sizeof *V);
    memcpy(T, cells->T, 3 * cells->nt * sizeof *T);
    for (t = 0; t < cells->nt; t++)
        mk[t] = cells->label[2 * t + 1] < 0 ? 2 : 1;
    vo = cells->nv, to = cells->nt;
    for (c = 0; c < n; c++) {
        memcpy(V + 3 * vo, comps[c].V, 3 * comps[c].nv * sizeof *V);
        for (t = 0; t < 3 * comps[c].nt; t++)
            T[3 * to + t] = (uint32_t)(comps[c].T[t] + vo);
        for (t = 0; t < comps[c].nt; t++)
            mk[to + t] = (int32_t)(10 + c);
        inner_point(comps + c, holes + 3 * c);
        vo += comps[c].nv, to += comps[c].nt;
    }
    memset(&plc, 0, sizeof plc);
    plc.V = V, plc.nv = nv, plc.T = T, plc.nt = nt, plc.marker = mk, plc.holes = holes,
    plc.nholes = n;
    svam_tet_options_init(&o);
    side = cells->box[3] - cells->box[0];
    o.radius_edge_ratio = quality;
    if (quality > 0)
        o.max_volume = pow(side / 12.0, 3) / 8.48528137423857;
    o.max_seconds = 60;
    memset(&tm, 0, sizeof tm);
    t0 = cpu_seconds();
    st = svam_tet_mesh_plc(ctx, &plc, &o, &tm);
    printf("{\"bench\": \"clean_tetgen_%s_q%.1f\", \"size\": %lu, \"tets\": %lu, \"status\": %d, "
           "\"seconds\": %.3f, \"throughput\": %.0f, \"peak_rss_mb\": %.1f}\n",
           what, quality, (unsigned long)plc.nt, (unsigned long)tm.nt, (int)st,
           cpu_seconds() - t0, (double)tm.nt / (cpu_seconds() - t0 + 1e-9), peak_rss_mb());
    if (st)
        fprintf(stderr, "%s\n", ctx->message);
    fflush(stdout);
    svam_tetmesh_free(ctx, &tm);
    free(V), free(T), free(mk), free(holes);
    return st == SVAM_OK;
}

int main(int argc, char **argv)
{
    svam_ctx ctx;
    svam_mesh *comps = NULL, outline;
    const char *const *names;
    size_t n = 0, c;
    svam_cells cells;
    svam_cells_options co;
    svam_cells_clean_report rep;
    int do_tet = 1, do_before = 1, comps_only = 0, no_decimate = 0, i;
    double min_edge_h = 0;
    svam_cells_clean_options clo;
    double t0;
    svam_status st;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--no-tetgen"))
            do_tet = 0;
        if (!strcmp(argv[i], "--min-edge") && i + 1 < argc)
            min_edge_h = atof(argv[++i]);
        if (!strcmp(argv[i], "--no-decimate"))
            no_decimate = 1;
        if (!strcmp(argv[i], "--components-only"))
            comps_only = 1;
        if (!strcmp(argv[i], "--no-before"))
            do_before = 0;
    }
    svam_ctx_init(&ctx);
    if (svam_demo_circuit(&ctx, &comps, &names, &n, &outline)) {
        fprintf(stderr, "%s\n", ctx.message);
        return 1;
    }
    svam_cells_options_init(&co);
    co.has_extra_bbox = 1;
    svam_mesh_bbox(&outline, co.extra_bbox);
    memset(&cells, 0, sizeof cells);
    if (svam_voronoi_cells(&ctx, comps, n, &co, &cells)) {
        fprintf(stderr, "%s\n", ctx.message);
        return 1;
    }
    if (do_tet && comps_only && svam_tet_available()) {
        svam_cells boxonly = cells;
        static const uint32_t bt[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                        1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
        static const int32_t bl[24] = {0, -1, 0, -1, 0, -1, 0, -1, 0, -1, 0, -1,
                                       0, -1, 0, -1, 0, -1, 0, -1, 0, -1, 0, -1};
        double bv[24];
        int k;
        for (k = 0; k < 8; k++) {
            bv[3 * k] = cells.box[(k == 1 || k == 2 || k == 5 || k == 6) ? 3 : 0];
            bv[3 * k + 1] = cells.box[(k == 2 || k == 3 || k == 6 || k == 7) ? 4 : 1];
            bv[3 * k + 2] = cells.box[k >= 4 ? 5 : 2];
        }
        boxonly.V = bv, boxonly.nv = 8, boxonly.T = (uint32_t *)bt, boxonly.nt = 12;
        boxonly.label = (int32_t *)bl;
        mesh_plc(&ctx, &boxonly, comps, n, 0, "components_only");
        mesh_plc(&ctx, &boxonly, comps, n, 1.6, "components_only");
        return 0;
    }
    if (do_tet && do_before && svam_tet_available()) {
        mesh_plc(&ctx, &cells, comps, n, 0, "before");
        mesh_plc(&ctx, &cells, comps, n, 1.6, "before");
    }
    angle_stats(&cells, "before");
    wedge_stats(&cells, "before");
    t0 = cpu_seconds();
    svam_cells_clean_options_init(&clo);
    clo.min_edge = min_edge_h * cells.spacing;
    if (no_decimate)
        clo.decimate_turn_deg = -1;
    st = svam_cells_clean(&ctx, &cells, comps, n, &clo, &rep);
    if (st) {
        fprintf(stderr, "%s\n", ctx.message);
        return 1;
    }
    printf("{\"bench\": \"clean_demo\", \"size\": %lu, \"seconds\": %.3f, \"throughput\": %.0f, "
           "\"peak_rss_mb\": %.1f, \"collapsed\": %lu, \"removed_triangles\": %lu, "
           "\"removed_vertices\": %lu, \"min_edge_before\": %.3g, \"min_edge_after\": %.3g, "
           "\"short_edges_left\": %lu, \"flipped\": %lu, \"spacing\": %g, \"nv\": %lu}\n",
           (unsigned long)(cells.nt + rep.removed_triangles), cpu_seconds() - t0,
           (double)(cells.nt + rep.removed_triangles) / (cpu_seconds() - t0 + 1e-9), peak_rss_mb(),
           (unsigned long)rep.collapsed_edges, (unsigned long)rep.removed_triangles,
           (unsigned long)rep.removed_vertices, rep.min_edge_before, rep.min_edge_after,
           (unsigned long)rep.short_edges_left, (unsigned long)rep.flipped_edges, cells.spacing, (unsigned long)cells.nv);
    angle_stats(&cells, "after");
    wedge_stats(&cells, "after");
    fflush(stdout);
    if (do_tet && svam_tet_available()) {
        mesh_plc(&ctx, &cells, comps, n, 0, "after");
        mesh_plc(&ctx, &cells, comps, n, 1.6, "after");
    }
    svam_cells_free(&ctx, &cells);
    for (c = 0; c < n; c++)
        svam_mesh_free(&ctx, comps + c);
    svam_free(&ctx, comps);
    svam_mesh_free(&ctx, &outline);
    return 0;
}
