/* svam/demo.c — the built-in demo circuit: six components of different shapes inside a
 * box outline, like the volumetric circuits of the SVAM paper (SMD-like boxes,
 * through-hole-like cylinders, one part rotated at an odd angle). */
#include "svam/svam.h"
#include "core/internal.h"

enum { DEMO_COMPONENTS = 6 };

static const char *const demo_names[DEMO_COMPONENTS] = {
    "R1 (SMD resistor)", "C1 (SMD capacitor)", "U1 (QFN chip)",
    "J1 (through-hole pin)", "Q1 (TO-92-like can, lying)", "L1 (inductor, rotated)",
};

static svam_status demo_part(svam_ctx *ctx, int i, svam_mesh *out)
{
    static const double r1[3] = {6.0, 3.0, 1.5}, c1[3] = {4.0, 2.0, 1.5};
    static const double u1[3] = {7.0, 7.0, 1.6}, l1[3] = {5.0, 3.0, 2.0};
    svam_placement p;
    memset(&p, 0, sizeof p);
    switch (i) {
    case 0:
        p.translate[0] = -10, p.translate[1] = 6, p.translate[2] = 0;
        return svam_shape_box(ctx, r1, &p, out);
    case 1:
        p.translate[0] = 9, p.translate[1] = 8, p.translate[2] = -1;
        return svam_shape_box(ctx, c1, &p, out);
    case 2:
        p.translate[0] = 0, p.translate[1] = -6, p.translate[2] = 1;
        return svam_shape_box(ctx, u1, &p, out);
    case 3:
        p.translate[0] = -11, p.translate[1] = -7, p.translate[2] = 0;
        return svam_shape_cylinder(ctx, 1.5, 8.0, 24, &p, out);
    case 4:
        p.rotate_deg[0] = 90;
        p.translate[0] = 11, p.translate[1] = -6, p.translate[2] = 0;
        return svam_shape_cylinder(ctx, 2.0, 5.0, 24, &p, out);
    default:
        p.rotate_deg[0] = 23, p.rotate_deg[1] = 37, p.rotate_deg[2] = 11;
        p.translate[0] = 0, p.translate[1] = 7, p.translate[2] = 0.5;
        return svam_shape_box(ctx, l1, &p, out);
    }
}

svam_status svam_demo_circuit(svam_ctx *ctx, svam_mesh **components, const char *const **names,
                              size_t *n, svam_mesh *outline)
{
    static const double outline_size[3] = {40.0, 30.0, 12.0};
    svam_mesh *parts;
    svam_status st;
    int i;
    *components = NULL;
    *n = 0;
    memset(outline, 0, sizeof *outline);
    parts = (svam_mesh *)svam__calloc(ctx, DEMO_COMPONENTS, sizeof *parts);
    if (!parts)
        return svam__nomem(ctx, "demo circuit");
    for (i = 0; i < DEMO_COMPONENTS; i++) {
        st = demo_part(ctx, i, &parts[i]);
        if (st)
            goto fail;
    }
    st = svam_shape_box(ctx, outline_size, NULL, outline);
    if (st)
        goto fail;
    *components = parts;
    *names = demo_names;
    *n = DEMO_COMPONENTS;
    return SVAM_OK;
fail:
    for (i = 0; i < DEMO_COMPONENTS; i++)
        svam_mesh_free(ctx, &parts[i]);
    svam__free(ctx, parts);
    return st;
}
