/* bench/repair_bench.c — throughput of the repairs that close broken meshes: a finely
 * tessellated sphere (default ~1M triangles) written as an unwelded triangle soup whose
 * copies of each vertex are perturbed by up to 1e-7 of the radius (so only a tolerance
 * weld closes it), with holes cut around 20 vertices; repaired with everything
 * (weld=auto, T-junctions, degenerate, duplicates, holes, orient, unreferenced), then the
 * exact self-union of two overlapping spheres. Prints one JSON line per figure and
 * whether the result is a valid solid.
 *   repair_bench [triangles] */
#define _XOPEN_SOURCE 700
#include "mesh_gen.h"
#include "svam/csg.h"
#include "svam/mesh.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static void figure(const char *name, size_t n, double s, double cpu, int valid)
{
    printf("{\"bench\": \"%s\", \"size\": %zu, \"seconds\": %.3f, \"cpu_seconds\": %.3f, "
           "\"throughput\": %.0f, \"peak_rss_mb\": %.1f, \"valid_solid\": %s}\n", name, n, s,
           cpu, (double)n / s, bench_peak_rss_mb(), valid ? "true" : "false");
    fflush(stdout);
}

/* deterministic hash in [0, 1) */
static double jitter(unsigned long long k)
{
    k ^= k >> 33;
    k *= 0xff51afd7ed558ccdULL;
    k ^= k >> 33;
    k *= 0xc4ceb9fe1a85ec53ULL;
    k ^= k >> 33;
    return (double)(k >> 11) / 9007199254740992.0;
}

/* the soup of g's sphere: 3 vertices per triangle, each copy moved by up to eps; the
 * triangles around every hole_step-th vertex (up to 20) are left out */
static void soup_of(const gen_mesh *g, double eps, size_t hole_step, gen_mesh *s)
{
    size_t t;
    int k;
    gen_init(s);
    for (t = 0; t < g->m.nt; t++) {
        uint32_t v[3];
        int skip = 0;
        for (k = 0; k < 3; k++) {
            uint32_t a = g->m.T[3 * t + k];
            skip |= a % hole_step == hole_step / 2 && a / hole_step < 20;
        }
        if (skip)
            continue;
        for (k = 0; k < 3; k++) {
            const double *p = g->m.V + 3 * g->m.T[3 * t + k];
            unsigned long long key = 3ULL * t + (unsigned long long)k;
            v[k] = gen_vertex(s, p[0] + eps * (jitter(key) - 0.5), p[1] + eps * (jitter(key + 7) - 0.5),
                              p[2] + eps * (jitter(key + 13) - 0.5));
        }
        gen_triangle(s, v[0], v[1], v[2]);
    }
}

static int valid(svam_ctx *ctx, const svam_mesh *m)
{
    svam_mesh_report r;
    svam_diagnose_options o;
    svam_diagnose_options_init(&o);
    o.skip_self_intersections = m->nt > 300000; /* the topology is what the repair sets */
    return svam_mesh_diagnose(ctx, m, &o, &r) == SVAM_OK && svam_mesh_report_is_solid(&r);
}

int main(int argc, char **argv)
{
    long want = argc > 1 ? atol(argv[1]) : 1000000;
    int nlat, nlon;
    const double c[3] = {0.25, -0.5, 1.0}, c2[3] = {5.25, -0.5, 1.0};
    gen_mesh g, s, two;
    svam_ctx ctx;
    svam_repair_options ro;
    svam_repair_report rr;
    svam_csg_union_report ur;
    svam_mesh out, united;
    double t, tc;
    if (want < 1000)
        want = 1000;
    nlat = (int)ceil(sqrt((double)want / 4.0)); /* 2·nlon·(nlat-1) triangles */
    nlon = 2 * nlat;
    gen_init(&g);
    gen_sphere(&g, c, 10.0, nlat, nlon);
    soup_of(&g, 1e-6, g.m.nv / 20, &s);
    svam_ctx_init(&ctx);

    svam_repair_options_init(&ro);
    ro.flags = SVAM_REPAIR_ALL | SVAM_REPAIR_WELD_NEAR;
    t = bench_now();
    tc = bench_process_cpu_seconds();
    if (svam_mesh_repair(&ctx, &s.m, &ro, &out, &rr) != SVAM_OK) {
        fprintf(stderr, "repair_bench: %s\n", ctx.message);
        return 1;
    }
    figure("repair_soup_all", s.m.nt, bench_now() - t, bench_process_cpu_seconds() - tc,
           valid(&ctx, &out));
    fprintf(stderr, "repair_bench: %zu triangles, weld tolerance %.3g, %zu vertices welded "
            "exactly, %zu within it, %zu holes filled of %zu\n", s.m.nt, rr.weld_tolerance_used,
            rr.vertices_welded, rr.vertices_welded_near, rr.holes_filled, rr.holes_found);
    svam_mesh_free(&ctx, &out);

    ro.flags = SVAM_REPAIR_WELD | SVAM_REPAIR_WELD_NEAR | SVAM_REPAIR_UNREFERENCED;
    t = bench_now();
    tc = bench_process_cpu_seconds();
    if (svam_mesh_repair(&ctx, &s.m, &ro, &out, &rr) != SVAM_OK) {
        fprintf(stderr, "repair_bench: %s\n", ctx.message);
        return 1;
    }
    figure("repair_soup_weld_auto", s.m.nt, bench_now() - t, bench_process_cpu_seconds() - tc,
           0);
    svam_mesh_free(&ctx, &out);
    gen_free(&s);
    gen_free(&g);

    /* two overlapping spheres of ~want/10 triangles each in one mesh, united */
    nlat = (int)ceil(sqrt((double)want / 40.0));
    nlon = 2 * nlat;
    gen_init(&two);
    gen_sphere(&two, c, 10.0, nlat, nlon);
    gen_sphere(&two, c2, 10.0, nlat, nlon);
    t = bench_now();
    tc = bench_process_cpu_seconds();
    if (svam_csg_self_union(&ctx, &two.m, NULL, &united, &ur) != SVAM_OK) {
        fprintf(stderr, "repair_bench: %s\n", ctx.message);
        return 1;
    }
    figure("repair_union_two_spheres", two.m.nt, bench_now() - t,
           bench_process_cpu_seconds() - tc, valid(&ctx, &united));
    svam_mesh_free(&ctx, &united);
    gen_free(&two);
    return 0;
}
