/* bench/layers_bench.c — interval volumes on a ~1M-tet jittered Kuhn grid of the unit cube
 * with a distance field (spherical shells clipped by the cube) and N = 10 layers.
 * Usage: layers_bench [cells_per_axis (55 ≈ 1M tets)] [layers]
 * Prints JSON lines: neighbours, build with a given neighbour table (classification,
 * volumes and output), and build computing the neighbours itself. */
#define _XOPEN_SOURCE 700
#include "svam/layers.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double peak_rss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

static uint64_t rng = 12345;

static double rnd(void)
{
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng >> 11) / 9007199254740992.0;
}

static int make_grid(svam_tetmesh *m, int n)
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    size_t nv = (size_t)(n + 1) * (n + 1) * (n + 1), t = 0;
    int i, j, k, s, a;
    memset(m, 0, sizeof *m);
    m->nv = nv;
    m->nt = 6 * (size_t)n * n * n;
    m->V = (double *)malloc(3 * nv * sizeof(double));
    m->T = (uint32_t *)malloc(4 * m->nt * sizeof(uint32_t));
    if (!m->V || !m->T)
        return 1;
    for (k = 0; k <= n; k++)
        for (j = 0; j <= n; j++)
            for (i = 0; i <= n; i++) {
                int idx[3] = {i, j, k};
                size_t v = ((size_t)k * (n + 1) + j) * (n + 1) + i;
                int inner = i > 0 && i < n && j > 0 && j < n && k > 0 && k < n;
                for (a = 0; a < 3; a++)
                    m->V[3 * v + (size_t)a] = (idx[a] + (inner ? 0.2 * (2 * rnd() - 1) : 0)) / n;
            }
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)
                for (s = 0; s < 6; s++) {
                    int c[3] = {i, j, k}, q;
                    uint32_t *T = m->T + 4 * t++;
                    const double *p[4];
                    double x[3], y[3], z[3], det;
                    for (q = 0; q < 4; q++) {
                        if (q > 0)
                            c[perm[s][q - 1]]++;
                        T[q] = (uint32_t)(((size_t)c[2] * (n + 1) + c[1]) * (n + 1) + c[0]);
                        p[q] = m->V + 3 * (size_t)T[q];
                    }
                    for (a = 0; a < 3; a++) {
                        x[a] = p[1][a] - p[0][a];
                        y[a] = p[2][a] - p[0][a];
                        z[a] = p[3][a] - p[0][a];
                    }
                    det = x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0]) +
                          x[2] * (y[0] * z[1] - y[1] * z[0]);
                    if (det < 0) {
                        uint32_t tmp = T[2];
                        T[2] = T[3];
                        T[3] = tmp;
                    }
                }
    return 0;
}

/* throughput is tets per wall-clock second; cpu_seconds is this process's CPU time (the
 * machine may be shared: tets per CPU second is the per-core figure). */
static void report(const char *what, size_t size, double sec, double cpu)
{
    printf("{\"bench\":\"%s\",\"size\":%zu,\"seconds\":%.6f,\"throughput\":%.1f,"
           "\"cpu_seconds\":%.6f,\"tets_per_cpu_second\":%.1f,\"peak_rss_mb\":%.1f}\n",
           what, size, sec, (double)size / sec, cpu, (double)size / cpu, peak_rss_mb());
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
    if (n < 1 || layers < 1 || make_grid(&m, n))
        return 1;
    u = (double *)malloc(m.nv * sizeof *u);
    if (!u)
        return 1;
    for (i = 0; i < m.nv; i++) {
        double dx = m.V[3 * i] - 0.31, dy = m.V[3 * i + 1] - 0.47, dz = m.V[3 * i + 2] - 0.52;
        u[i] = sqrt(dx * dx + dy * dy + dz * dz) / 0.9;
    }
    svam_ctx_init(&ctx);
    t0 = now();
    c0 = cpu_now();
    if (svam_layers_tet_neighbors(&ctx, &m, &nb) != SVAM_OK) {
        fprintf(stderr, "%s\n", ctx.message);
        return 1;
    }
    sec = now() - t0;
    report("layers_neighbors", m.nt, sec, cpu_now() - c0);
    svam_layers_options_init(&o);
    o.layers = layers;
    o.neighbors = nb;
    for (rep = 0; rep < 3; rep++) {
        t0 = now();
        c0 = cpu_now();
        if (svam_layers_build(&ctx, &m, u, &o, &r) != SVAM_OK) {
            fprintf(stderr, "%s\n", ctx.message);
            return 1;
        }
        sec = now() - t0;
        cpu = cpu_now() - c0;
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
    t0 = now();
    c0 = cpu_now();
    if (svam_layers_build(&ctx, &m, u, &o, &r) != SVAM_OK)
        return 1;
    sec = now() - t0;
    report("layers_build_total", m.nt, sec, cpu_now() - c0);
    svam_layers_result_free(&ctx, &r);
    svam_layers_neighbors_free(&ctx, nb);
    free(u);
    free(m.V);
    free(m.T);
    return 0;
}
