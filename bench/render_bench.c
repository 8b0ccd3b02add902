/* bench/render_bench.c — exact plane sections of a big torus, and a 1200-pixel PNG
 * raster of three layers. One JSON line per figure; "size" is the triangle count.
 *   render_bench [quads_around (default 1000)] */
#define _XOPEN_SOURCE 700
#include "render_shapes.h"
#include "svam/render.h"
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double peak_rss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

int main(int argc, char **argv)
{
    int n = argc > 1 ? atoi(argv[1]) : 1000;
    svam_mesh t = torus(3, 1, n, n / 2), s = sphere(0, 0, 0, 1.5, n, n / 2),
              b = box(-4.5, -4.5, -1.2, 4.5, 4.5, 1.2);
    svam_render_layer L[3] = {{NULL, SVAM_RENDER_RGB_MATERIAL_2, 0, "box", NULL, NULL, 0},
                              {NULL, SVAM_RENDER_RGB_MATERIAL_1, 0, "torus", NULL, NULL, 0},
                              {NULL, SVAM_RENDER_RGB_COMPONENT, 0, "sphere", NULL, NULL, 0}};
    svam_ctx ctx;
    svam_polygons p;
    uint8_t *rgb;
    uint32_t w, h;
    double t0, dt;
    svam_ctx_init(&ctx);
    L[0].mesh = &b;
    L[1].mesh = &t;
    L[2].mesh = &s;
    t0 = now();
    if (svam_render_section(&ctx, &t, 2, 0.3, &p)) {
        fprintf(stderr, "render_bench: %s\n", ctx.message);
        return 1;
    }
    dt = now() - t0;
    printf("{\"bench\": \"render_section_torus\", \"size\": %lu, \"seconds\": %.4f, "
           "\"throughput\": %.0f, \"loops\": %lu, \"points\": %lu, \"peak_rss_mb\": %.1f}\n",
           (unsigned long)t.nt, dt, t.nt / dt, (unsigned long)p.nloops, (unsigned long)p.np,
           peak_rss_mb());
    svam_polygons_free(&ctx, &p);
    t0 = now();
    if (svam_render_section_rgb(&ctx, L, 3, 2, 0.3, NULL, &rgb, &w, &h)) {
        fprintf(stderr, "render_bench: %s\n", ctx.message);
        return 1;
    }
    dt = now() - t0;
    printf("{\"bench\": \"render_png_raster_3_layers\", \"size\": %lu, \"seconds\": %.4f, "
           "\"throughput\": %.0f, \"pixels\": %lu, \"peak_rss_mb\": %.1f}\n",
           (unsigned long)(t.nt + s.nt + b.nt), dt, (t.nt + s.nt + b.nt) / dt,
           (unsigned long)w * h, peak_rss_mb());
    svam_render_rgb_free(&ctx, rgb);
    free_mesh(&t);
    free_mesh(&s);
    free_mesh(&b);
    return 0;
}
