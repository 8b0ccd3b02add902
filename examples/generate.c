/* examples/generate.c — svam as a library: read two component STLs and an outline,
 * generate the SVAM with a progress callback and a counting allocator, write the two
 * material meshes. Build against an installed svam:
 *     cc -std=c99 generate.c $(pkg-config --cflags --libs svam) -o generate
 *     ./generate a.stl b.stl outline.stl OUTDIR [SPACING]
 * SPACING (mm) coarsens the surface sampling and the tet mesh (0 or absent: automatic).
 */
#include <svam/svam.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct counting {
    long live, total;
} counting;

static void *count_malloc(void *user, size_t n)
{
    counting *c = (counting *)user;
    void *p = malloc(n);
    if (p)
        c->live++, c->total++;
    return p;
}

static void *count_realloc(void *user, void *p, size_t n)
{
    counting *c = (counting *)user;
    void *q = realloc(p, n);
    if (q && !p)
        c->live++, c->total++;
    return q;
}

static void count_free(void *user, void *p)
{
    counting *c = (counting *)user;
    if (p)
        c->live--;
    free(p);
}

static int on_progress(void *user, const char *stage, double fraction)
{
    (void)user;
    printf("progress %s %.2f\n", stage, fraction);
    return 0; /* nonzero would cancel */
}

int main(int argc, char **argv)
{
    svam_ctx ctx;
    counting cnt = {0, 0};
    svam_mesh parts[2], outline;
    svam_input in[2];
    svam_options opt;
    svam_result res;
    svam_repair_options ro;
    char path[4096];
    int i, rc = 1, write_failed = 0;

    if (argc != 5 && argc != 6) {
        fprintf(stderr, "usage: %s A.stl B.stl OUTLINE.stl OUTDIR [SPACING]\n", argv[0]);
        return 2;
    }
    memset(parts, 0, sizeof parts);
    memset(&outline, 0, sizeof outline);
    svam_ctx_init(&ctx);
    ctx.allocator.malloc_fn = count_malloc;
    ctx.allocator.realloc_fn = count_realloc;
    ctx.allocator.free_fn = count_free;
    ctx.allocator.user = &cnt;
    ctx.progress = on_progress;
    svam_repair_options_init(&ro);
    ro.flags = SVAM_REPAIR_WELD | SVAM_REPAIR_UNREFERENCED; /* STL is a triangle soup */

    for (i = 0; i < 3; i++) {
        svam_mesh raw, *dst = i < 2 ? &parts[i] : &outline;
        svam_status st = svam_io_read_mesh(&ctx, argv[1 + i], NULL, &raw);
        if (st == SVAM_OK) {
            st = svam_mesh_repair(&ctx, &raw, &ro, dst, NULL);
            svam_mesh_free(&ctx, &raw);
        }
        if (st != SVAM_OK) {
            fprintf(stderr, "%s\n", ctx.message);
            goto done;
        }
        if (i < 2)
            in[i].mesh = &parts[i], in[i].name = argv[1 + i];
    }
    svam_options_init(&opt);
    opt.layers = 6;
    if (argc == 6) {
        opt.spacing = atof(argv[5]);
        opt.mesh_size = 1.5 * opt.spacing;
    }
    if (svam_generate(&ctx, in, 2, &outline, &opt, &res)) {
        fprintf(stderr, "svam_generate: %s\n", ctx.message);
        goto done;
    }
    for (i = 0; i < 2; i++) {
        snprintf(path, sizeof path, "%s/material_%d.stl", argv[4], i + 1);
        if (svam_io_write_mesh(&ctx, path, &res.material[i], SVAM_FORMAT_STL_BINARY)) {
            fprintf(stderr, "%s\n", ctx.message);
            write_failed = 1;
        }
        printf("material_%d: %lu triangles, volume %.6g\n", i + 1,
               (unsigned long)res.material[i].nt, res.report.volume[i]);
    }
    printf("stretch %.4g, f_c %.4g GHz\n", res.report.stretch, res.report.f_c * 1e-9);
    svam_result_free(&ctx, &res);
    rc = write_failed ? 3 : 0;
done:
    svam_mesh_free(&ctx, &parts[0]);
    svam_mesh_free(&ctx, &parts[1]);
    svam_mesh_free(&ctx, &outline);
    printf("allocations: %ld, still live: %ld\n", cnt.total, cnt.live);
    return rc != 0 || cnt.live != 0;
}
