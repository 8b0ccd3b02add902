/* bench/tet_bench.c — TetGen through the shim: Delaunay of random points, and a quality
 * mesh of a box with cubic holes, isolated (fork + pipe) and in-process.
 * Usage: tet_bench [points (200000)] [holes per axis (3)] [max_volume (0.002)]
 * Prints JSON lines {"bench","size","seconds","throughput","peak_rss_mb",...}; the
 * throughput is tets per (wall) second; peak_rss_mb is the larger of this process and its
 * TetGen children; cpu_seconds counts both. */
#define _XOPEN_SOURCE 700
#include "svam/tet.h"
#include "bench_util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

/* CPU seconds of this process and its waited-for TetGen children: the figure that
 * stays meaningful on a loaded machine. */
static void box(double *V, uint32_t *T, uint32_t base, const double lo[3], const double hi[3])
{
    static const uint32_t tri[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                                        {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    int i, k;
    for (i = 0; i < 8; i++) {
        V[3 * (base + i)] = (i == 1 || i == 2 || i == 5 || i == 6) ? hi[0] : lo[0];
        V[3 * (base + i) + 1] = (i == 2 || i == 3 || i == 6 || i == 7) ? hi[1] : lo[1];
        V[3 * (base + i) + 2] = i >= 4 ? hi[2] : lo[2];
    }
    for (i = 0; i < 12; i++)
        for (k = 0; k < 3; k++)
            T[3 * i + k] = base + tri[i][k];
}

static void bench_delaunay(size_t n)
{
    svam_ctx ctx;
    svam_tetmesh m;
    double *P = (double *)malloc(n * 3 * sizeof(double)), t0, t, c0;
    uint64_t s = 42;
    size_t i;
    svam_status st;
    svam_ctx_init(&ctx);
    for (i = 0; i < 3 * n; i++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        P[i] = (double)(s >> 11) / 9007199254740992.0;
    }
    t0 = bench_now(), c0 = bench_cpu_seconds();
    st = svam_tet_delaunay(&ctx, P, n, &m);
    t = bench_now() - t0, c0 = bench_cpu_seconds() - c0;
    if (st != SVAM_OK)
        fprintf(stderr, "delaunay: %s\n", ctx.message);
    else
        printf("{\"bench\":\"tet_delaunay_random\",\"size\":%lu,\"seconds\":%.4f,\"throughput\":%.0f,"
               "\"peak_rss_mb\":%.1f,\"tets\":%lu,\"cpu_seconds\":%.4f}\n",
               (unsigned long)n, t, (double)m.nt / t, bench_peak_rss_mb(), (unsigned long)m.nt, c0);
    svam_tetmesh_free(&ctx, &m);
    free(P);
}

static void bench_plc(int per_axis, double max_volume, int isolate)
{
    size_t nb = 1 + (size_t)per_axis * per_axis * per_axis, b = 1;
    double *V = (double *)malloc(nb * 8 * 3 * sizeof(double));
    uint32_t *T = (uint32_t *)malloc(nb * 12 * 3 * sizeof(uint32_t));
    double *H = (double *)malloc((nb - 1) * 3 * sizeof(double));
    double lo[3] = {0, 0, 0}, hi[3] = {10, 10, 10}, t0, t, c0;
    svam_ctx ctx;
    svam_plc plc;
    svam_tet_options o;
    svam_tetmesh m;
    svam_status st;
    int i, j, k;
    svam_ctx_init(&ctx);
    box(V, T, 0, lo, hi);
    for (i = 0; i < per_axis; i++)
        for (j = 0; j < per_axis; j++)
            for (k = 0; k < per_axis; k++, b++) {
                double step = 10.0 / per_axis, c[3], l[3], h[3];
                int a;
                c[0] = (i + 0.5) * step, c[1] = (j + 0.5) * step, c[2] = (k + 0.5) * step;
                for (a = 0; a < 3; a++)
                    l[a] = c[a] - 0.25 * step, h[a] = c[a] + 0.25 * step, H[3 * (b - 1) + a] = c[a];
                box(V, T + 36 * b, (uint32_t)(8 * b), l, h);
            }
    memset(&plc, 0, sizeof plc);
    plc.V = V, plc.nv = 8 * nb, plc.T = T, plc.nt = 12 * nb, plc.holes = H, plc.nholes = nb - 1;
    svam_tet_options_init(&o);
    o.max_volume = max_volume;
    o.radius_edge_ratio = 1.5;
    o.isolate = isolate;
    t0 = bench_now(), c0 = bench_cpu_seconds();
    st = svam_tet_mesh_plc(&ctx, &plc, &o, &m);
    t = bench_now() - t0, c0 = bench_cpu_seconds() - c0;
    if (st != SVAM_OK)
        fprintf(stderr, "plc: %s\n", ctx.message);
    else
        printf("{\"bench\":\"tet_plc_box_holes_%s\",\"size\":%lu,\"seconds\":%.4f,\"throughput\":%.0f,"
               "\"peak_rss_mb\":%.1f,\"holes\":%lu,\"vertices\":%lu,\"max_volume\":%g,\"cpu_seconds\":%.4f}\n",
               isolate ? "isolated" : "in_process", (unsigned long)m.nt, t, (double)m.nt / t,
               bench_peak_rss_mb(), (unsigned long)(nb - 1), (unsigned long)m.nv, max_volume, c0);
    svam_tetmesh_free(&ctx, &m);
    free(V), free(T), free(H);
}

int main(int argc, char **argv)
{
    size_t n = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 200000;
    int per_axis = argc > 2 ? atoi(argv[2]) : 3;
    double max_volume = argc > 3 ? atof(argv[3]) : 0.002;
    if (!svam_tet_available()) {
        fprintf(stderr, "tet_bench: built without TetGen\n");
        return 0;
    }
    bench_delaunay(n);
    bench_plc(per_axis, max_volume, 1);
    bench_plc(per_axis, max_volume, 0);
    return 0;
}
