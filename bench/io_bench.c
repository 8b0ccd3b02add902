/* bench/io_bench.c — read/write timings of binary STL, ASCII STL and OBJ for a mesh of
 * N triangles (default 1,000,000). JSON lines (wall "seconds" and "cpu_seconds").
 * Usage: io_bench [triangles] [dir]
 * Based on: nothing beyond the io module itself. */
#define _XOPEN_SOURCE 700
#include "svam/io.h"
#include "bench_util.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

/* A grid surface of about nt triangles with float-representable coordinates. */
static svam_mesh grid(size_t nt)
{
    size_t n = 1, i, j, k = 0;
    svam_mesh m;
    while (2 * n * n < nt)
        n++;
    m.nv = (n + 1) * (n + 1);
    m.nt = 2 * n * n;
    m.V = (double *)malloc(m.nv * 3 * sizeof(double));
    m.T = (uint32_t *)malloc(m.nt * 3 * sizeof(uint32_t));
    for (i = 0; i <= n; i++)
        for (j = 0; j <= n; j++, k++) {
            m.V[3 * k] = (double)(float)(0.37 * (double)i);
            m.V[3 * k + 1] = (double)(float)(0.41 * (double)j);
            m.V[3 * k + 2] = (double)(float)(0.01 * (double)((i * 7 + j * 13) % 17));
        }
    for (i = 0, k = 0; i < n; i++)
        for (j = 0; j < n; j++) {
            uint32_t a = (uint32_t)(i * (n + 1) + j), b = a + 1, c = a + (uint32_t)n + 1,
                     d = c + 1;
            uint32_t t[6] = {a, b, d, a, d, c};
            memcpy(m.T + 6 * k++, t, sizeof t);
        }
    return m;
}

static void one(svam_ctx *ctx, const svam_mesh *m, const char *dir, const char *name,
                svam_mesh_format fmt)
{
    char path[4096];
    svam_mesh r;
    double t0, tw, tr, c0, cw, cr;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    t0 = bench_now();
    c0 = bench_process_cpu_seconds();
    if (svam_io_write_mesh(ctx, path, m, fmt)) {
        fprintf(stderr, "%s\n", ctx->message);
        exit(1);
    }
    tw = bench_now() - t0;
    cw = bench_process_cpu_seconds() - c0;
    t0 = bench_now();
    c0 = bench_process_cpu_seconds();
    if (svam_io_read_mesh(ctx, path, NULL, &r)) {
        fprintf(stderr, "%s\n", ctx->message);
        exit(1);
    }
    tr = bench_now() - t0;
    cr = bench_process_cpu_seconds() - c0;
    printf("{\"bench\": \"io_write_%s\", \"size\": %zu, \"seconds\": %.4f, \"throughput\": %.0f, "
           "\"cpu_seconds\": %.4f, \"peak_rss_mb\": %.1f}\n",
           name, m->nt, tw, (double)m->nt / tw, cw, bench_peak_rss_mb());
    printf("{\"bench\": \"io_read_%s\", \"size\": %zu, \"seconds\": %.4f, \"throughput\": %.0f, "
           "\"cpu_seconds\": %.4f, \"peak_rss_mb\": %.1f}\n",
           name, r.nt, tr, (double)r.nt / tr, cr, bench_peak_rss_mb());
    fflush(stdout);
    svam_mesh_free(ctx, &r);
    unlink(path);
}

int main(int argc, char **argv)
{
    size_t nt = argc > 1 ? (size_t)strtoul(argv[1], NULL, 10) : 1000000;
    const char *dir = argc > 2 ? argv[2] : ".";
    svam_ctx ctx;
    svam_mesh m = grid(nt);
    svam_ctx_init(&ctx);
    one(&ctx, &m, dir, "binary.stl", SVAM_FORMAT_STL_BINARY);
    one(&ctx, &m, dir, "ascii.stl", SVAM_FORMAT_STL_ASCII);
    one(&ctx, &m, dir, "mesh.obj", SVAM_FORMAT_OBJ);
    free(m.V);
    free(m.T);
    return 0;
}
