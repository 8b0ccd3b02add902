/* tests/svam/scene.h — small circuits built from the library's shapes, shared by the
 * pipeline test programs: components (up to 24) and a box outline. */
#ifndef SVAM_TEST_SCENE_H
#define SVAM_TEST_SCENE_H

#include "harness.h"
#include "svam/svam.h"

#include <string.h>

typedef struct scene {
    svam_mesh parts[24];
    svam_input in[24];
    size_t n;
    svam_mesh outline;
} scene;

static inline void scene_free(svam_ctx *ctx, scene *s)
{
    size_t i;
    for (i = 0; i < s->n; i++)
        svam_mesh_free(ctx, &s->parts[i]);
    svam_mesh_free(ctx, &s->outline);
    memset(s, 0, sizeof *s);
}

static inline void scene_add_box(svam_ctx *ctx, scene *s, double sx, double sy, double sz,
                          double x, double y, double z, double rx, double ry, double rz)
{
    double size[3];
    svam_placement p;
    size[0] = sx, size[1] = sy, size[2] = sz;
    memset(&p, 0, sizeof p);
    p.translate[0] = x, p.translate[1] = y, p.translate[2] = z;
    p.rotate_deg[0] = rx, p.rotate_deg[1] = ry, p.rotate_deg[2] = rz;
    CHECK_STATUS(svam_shape_box(ctx, size, &p, &s->parts[s->n]), SVAM_OK);
    s->in[s->n].mesh = &s->parts[s->n];
    s->in[s->n].name = "box";
    s->n++;
}

static inline void scene_outline(svam_ctx *ctx, scene *s, double sx, double sy, double sz)
{
    double size[3];
    size[0] = sx, size[1] = sy, size[2] = sz;
    CHECK_STATUS(svam_shape_box(ctx, size, NULL, &s->outline), SVAM_OK);
}

/* Two boxes side by side in an 18×10×8 outline: the small scene most tests use. */
static inline void two_box_scene(svam_ctx *ctx, scene *s)
{
    memset(s, 0, sizeof *s);
    scene_add_box(ctx, s, 3, 2, 2, -4, 0, 0, 0, 0, 0);
    scene_add_box(ctx, s, 2, 2, 2, 4, 0, 0, 0, 0, 0);
    scene_outline(ctx, s, 18, 10, 8);
}

/* The library's demo circuit (six components in its outline). */
static inline void scene_demo(svam_ctx *ctx, scene *s)
{
    svam_mesh *parts;
    const char *const *names;
    size_t i;
    memset(s, 0, sizeof *s);
    CHECK_STATUS(svam_demo_circuit(ctx, &parts, &names, &s->n, &s->outline), SVAM_OK);
    for (i = 0; i < s->n; i++) {
        s->parts[i] = parts[i];
        s->in[i].mesh = &s->parts[i];
        s->in[i].name = names[i];
    }
    svam_free(ctx, parts);
}

#endif
