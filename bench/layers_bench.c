/* bench/layers_bench.c — interval volumes on a ~1M-tet jittered Kuhn grid of the unit cube
 * with a distance field (spherical shells clipped by the cube) and N = 10 layers.
 * Usage: layers_bench [cells_per_axis (55 ≈ 1M tets)] [layers]
 * Prints JSON lines: neighbours, build with a given neighbour table (classification,
 * volumes and output), build computing the neighbours itself, a build where the field
 * is quantised so that levels pass through vertices (the tie clean-up path), and the
 * neighbours again, best of three on memory the allocator has handed out before (the
 * first line runs on memory the process never touched: on a virtual machine the page
 * faults of its 25 MB can cost twice the work itself).
 * Based on: nothing beyond the layers module and the tests' Kuhn grid. */
#define _XOPEN_SOURCE 700
#include "layers_grid.h"
#include "svam/layers.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

/* throughput is tets per wall-clock second; cpu_seconds is this process's CPU time (the
 * machine may be shared: tets per CPU second is the per-core figure). */
static void report(const char *what, size_t size, double sec, double cpu)
{
    printf("{\"bench\":\"%s\",\"size\":%zu,\"seconds\":%.6f,\"throughput\":%.1f,"
           "\"cpu_seconds\":%.6f,\"tets_per_cpu_second\":%.1f,\"peak_rss_mb\":%.1f}\n",
           what, size, sec, (double)size / sec, cpu, (double)size / cpu, bench_peak_rss_mb());
    fflush(stdout);
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 55, layers = argc > 2 ? atoi(argv[2]) : 10;
    svam_ctx ctx;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    uint32_t *nb = NULL;
    double *u, t0, c0, best = 1e30, best_cpu = 1e30, sec, cpu;
    size_t i;
    int rep;
    grid_rng rng = {12345};
    if (n < 1 || layers < 1 || grid_mesh(&m, n, 0.2, &rng))
        return 1;
    u = (double *)malloc(m.nv * sizeof *u);
    if (!u)
        return 1;
    for (i = 0; i < m.nv; i++) {
        double dx = m.V[3 * i] - 0.31, dy = m.V[3 * i + 1] - 0.47, dz = m.V[3 * i + 2] - 0.52;
        u[i] = sqrt(dx * dx + dy * dy + dz * dz) / 0.9;
    }
    svam_ctx_init(&ctx);
    t0 = bench_now();
    c0 = bench_process_cpu_seconds();
    if (svam_layers_tet_neighbors(&ctx, &m, &nb) != SVAM_OK) {
        fprintf(stderr, "%s\n", ctx.message);
        return 1;
    }
    sec = bench_now() - t0;
    report("layers_neighbors", m.nt, sec, bench_process_cpu_seconds() - c0);
    svam_layers_options_init(&o);
    o.layers = layers;
    o.neighbors = nb;
    for (rep = 0; rep < 3; rep++) {
        t0 = bench_now();
        c0 = bench_process_cpu_seconds();
        if (svam_layers_build(&ctx, &m, u, &o, &r) != SVAM_OK) {
            fprintf(stderr, "%s\n", ctx.message);
            return 1;
        }
        sec = bench_now() - t0;
        cpu = bench_process_cpu_seconds() - c0;
        best = sec < best ? sec : best;
        best_cpu = cpu < best_cpu ? cpu : best_cpu;
        if (rep == 0)
            fprintf(stderr, "layers_bench: %zu tets, N = %d: material 1 %zu triangles, material 2 "
                    "%zu triangles, volumes %.6f + %.6f\n", m.nt, layers, r.material[0].nt,
                    r.material[1].nt, r.volume[0], r.volume[1]);
        svam_layers_result_free(&ctx, &r);
    }
    report("layers_build_given_neighbors", m.nt, best, best_cpu);
    o.neighbors = NULL;
    t0 = bench_now();
    c0 = bench_process_cpu_seconds();
    if (svam_layers_build(&ctx, &m, u, &o, &r) != SVAM_OK)
        return 1;
    sec = bench_now() - t0;
    report("layers_build_total", m.nt, sec, bench_process_cpu_seconds() - c0);
    svam_layers_result_free(&ctx, &r);
    /* Ties: the field quantised to 1/(4N), so levels pass through vertices and the
     * surfaces need the full cleanup (cancellation, edge pairing, vertex copies). */
    for (i = 0; i < m.nv; i++)
        u[i] = floor(u[i] * 4 * layers + 0.5) / (4.0 * layers);
    o.neighbors = nb;
    t0 = bench_now();
    c0 = bench_process_cpu_seconds();
    if (svam_layers_build(&ctx, &m, u, &o, &r) != SVAM_OK)
        return 1;
    sec = bench_now() - t0;
    report("layers_build_ties_given_neighbors", m.nt, sec, bench_process_cpu_seconds() - c0);
    svam_layers_result_free(&ctx, &r);
    best = best_cpu = 1e30;
    for (rep = 0; rep < 3; rep++) {
        svam_layers_neighbors_free(&ctx, nb);
        t0 = bench_now();
        c0 = bench_process_cpu_seconds();
        if (svam_layers_tet_neighbors(&ctx, &m, &nb) != SVAM_OK)
            return 1;
        sec = bench_now() - t0;
        cpu = bench_process_cpu_seconds() - c0;
        best = sec < best ? sec : best;
        best_cpu = cpu < best_cpu ? cpu : best_cpu;
    }
    report("layers_neighbors_warm", m.nt, best, best_cpu);
    svam_layers_neighbors_free(&ctx, nb);
    free(u);
    grid_free(&m);
    return 0;
}
