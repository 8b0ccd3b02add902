/* tests/embed/consumer/consumer.c — a C99 program built against svam as a meson
 * subproject: one small generation (two boxes in a box outline), checked for
 * conservation of volume. Prints "consumer ok VERSION" on success.
 * Based on: the minimal use in include/svam/svam.h. */
#include <svam/svam.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

static int make_scene(svam_ctx *ctx, svam_mesh parts[2], svam_mesh *outline)
{
    const double size_a[3] = {5, 5, 4}, size_b[3] = {6, 6, 6}, size_o[3] = {30, 20, 10};
    svam_placement pa = {{0, 0, 0}, {-7.5, -2.5, 0}};
    svam_placement pb = {{30, 0, 0}, {6, 1, 0}};
    return svam_shape_box(ctx, size_a, &pa, &parts[0]) ||
           svam_shape_box(ctx, size_b, &pb, &parts[1]) ||
           svam_shape_box(ctx, size_o, NULL, outline);
}

int main(void)
{
    svam_ctx ctx;
    svam_mesh parts[2], outline;
    svam_input in[2];
    svam_options opt;
    svam_result res;
    int rc = 1;

    memset(parts, 0, sizeof parts);
    memset(&outline, 0, sizeof outline);
    svam_ctx_init(&ctx);
    if (strcmp(svam_version(), SVAM_VERSION_STRING) != 0) {
        fprintf(stderr, "runtime %s, header %s\n", svam_version(), SVAM_VERSION_STRING);
        return 1;
    }
    if (make_scene(&ctx, parts, &outline)) {
        fprintf(stderr, "shapes: %s\n", ctx.message);
        goto done;
    }
    in[0].mesh = &parts[0], in[0].name = "a";
    in[1].mesh = &parts[1], in[1].name = "b";
    svam_options_init(&opt);
    opt.layers = 3;
    opt.spacing = 2;
    opt.mesh_size = 3;
    if (svam_generate(&ctx, in, 2, &outline, &opt, &res)) {
        fprintf(stderr, "svam_generate: %s\n", ctx.message);
        goto done;
    }
    if (res.material[0].nt > 0 && res.material[1].nt > 0 && res.report.volume_error < 1e-5) {
        printf("consumer ok %s\n", svam_version());
        rc = 0;
    } else {
        fprintf(stderr, "unexpected result: %lu and %lu triangles, volume error %g\n",
                (unsigned long)res.material[0].nt, (unsigned long)res.material[1].nt,
                res.report.volume_error);
    }
    svam_result_free(&ctx, &res);
done:
    svam_mesh_free(&ctx, &parts[0]);
    svam_mesh_free(&ctx, &parts[1]);
    svam_mesh_free(&ctx, &outline);
    return rc;
}
