/* bench/mesh_bench.c — diagnosis of a finely tessellated sphere (default ~1M triangles):
 * topology only, and with the exact self-intersection test; repair (weld + orient) of the
 * same mesh, and tolerance welding of it as a triangle soup. Prints one JSON line per
 * figure.
 *   mesh_bench [triangles] */
#define _XOPEN_SOURCE 700
#include "mesh_gen.h"
#include "svam/mesh.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

/* wall seconds, plus CPU seconds (the machine may be shared) */
static void figure(const char *name, size_t n, double s, double cpu)
{
    printf("{\"bench\": \"%s\", \"size\": %zu, \"seconds\": %.3f, \"cpu_seconds\": %.3f, "
           "\"throughput\": %.0f, \"peak_rss_mb\": %.1f}\n", name, n, s, cpu, (double)n / s,
           bench_peak_rss_mb());
    fflush(stdout);
}

int main(int argc, char **argv)
{
    long want = argc > 1 ? atol(argv[1]) : 1000000;
    int nlat, nlon;
    const double c[3] = {0.25, -0.5, 1.0};
    gen_mesh g;
    svam_ctx ctx;
    svam_mesh_report r;
    svam_diagnose_options o;
    double t, tc;
    if (want < 100)
        want = 100;
    /* 2·nlon·(nlat-1) triangles with nlon = 2·nlat */
    nlat = (int)ceil(sqrt((double)want / 4.0));
    nlon = 2 * nlat;
    gen_init(&g);
    gen_sphere(&g, c, 10.0, nlat, nlon);
    svam_ctx_init(&ctx);
    svam_diagnose_options_init(&o);

    o.skip_self_intersections = 1;
    t = bench_now();
    tc = bench_process_cpu_seconds();
    if (svam_mesh_diagnose(&ctx, &g.m, &o, &r) != SVAM_OK) {
        fprintf(stderr, "mesh_bench: %s\n", ctx.message);
        return 1;
    }
    figure("mesh_diagnose_topology", g.m.nt, bench_now() - t, bench_process_cpu_seconds() - tc);

    o.skip_self_intersections = 0;
    t = bench_now();
    tc = bench_process_cpu_seconds();
    if (svam_mesh_diagnose(&ctx, &g.m, &o, &r) != SVAM_OK) {
        fprintf(stderr, "mesh_bench: %s\n", ctx.message);
        return 1;
    }
    figure("mesh_diagnose_full", g.m.nt, bench_now() - t, bench_process_cpu_seconds() - tc);
    if (!svam_mesh_report_is_solid(&r)) {
        char text[512];
        svam_mesh_report_describe(&r, text, sizeof text);
        fprintf(stderr, "mesh_bench: the sphere is not a valid solid: %s\n", text);
        return 1;
    }
    {
        svam_repair_options ro;
        svam_repair_report rr;
        svam_mesh out;
        svam_repair_options_init(&ro);
        ro.flags = SVAM_REPAIR_WELD | SVAM_REPAIR_ORIENT | SVAM_REPAIR_OUTWARD;
        t = bench_now();
        tc = bench_process_cpu_seconds();
        if (svam_mesh_repair(&ctx, &g.m, &ro, &out, &rr) != SVAM_OK) {
            fprintf(stderr, "mesh_bench: %s\n", ctx.message);
            return 1;
        }
        figure("mesh_repair_weld_orient", g.m.nt, bench_now() - t, bench_process_cpu_seconds() - tc);
        svam_mesh_free(&ctx, &out);
    }
    {
        /* the same sphere as an STL-like soup (3 vertices per triangle), welded with a
         * tolerance */
        gen_mesh soup;
        svam_repair_options ro;
        svam_repair_report rr;
        svam_mesh out;
        size_t f;
        int k;
        gen_init(&soup);
        for (f = 0; f < g.m.nt; f++) {
            uint32_t id[3];
            for (k = 0; k < 3; k++) {
                const double *p = g.m.V + 3 * (size_t)g.m.T[3 * f + (size_t)k];
                id[k] = gen_vertex(&soup, p[0], p[1], p[2]);
            }
            gen_triangle(&soup, id[0], id[1], id[2]);
        }
        svam_repair_options_init(&ro);
        ro.flags = SVAM_REPAIR_WELD_NEAR;
        ro.weld_tolerance = 1e-6;
        t = bench_now();
        tc = bench_process_cpu_seconds();
        if (svam_mesh_repair(&ctx, &soup.m, &ro, &out, &rr) != SVAM_OK) {
            fprintf(stderr, "mesh_bench: %s\n", ctx.message);
            return 1;
        }
        figure("mesh_repair_weld_near_soup", soup.m.nt, bench_now() - t, bench_process_cpu_seconds() - tc);
        if (out.nv != g.m.nv) {
            fprintf(stderr, "mesh_bench: near weld left %zu vertices, expected %zu\n", out.nv,
                    g.m.nv);
            return 1;
        }
        svam_mesh_free(&ctx, &out);
        gen_free(&soup);
    }
    gen_free(&g);
    return 0;
}
