/* cli/cmd_slice.c — `svam slice OUTDIR --plane z=0 -o cut.svg|cut.png`: pictures of exact
 * plane sections of a generated SVAM (material 1, material 2, components, outline).
 * Based on: svam/render.h (edge-keyed exact sections, scanline fill). */
#define _XOPEN_SOURCE 700
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/render.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int svam_cli_slice(int argc, char **argv);
int svam__cli_read_welded(svam_ctx *ctx, const char *path, svam_mesh *out);
int svam__cli_read_outdir(svam_ctx *ctx, const char *dir, int with_components, svam_mesh *meshes,
                          size_t cap, size_t *n, size_t *n_components, int *has_outline);

#define MAX_PLANES 64
#define MAX_MESHES 260

static void slice_usage(FILE *f)
{
    fprintf(f,
            "usage: svam slice OUTDIR --plane AXIS=VALUE [--plane ...] -o OUT.svg|OUT.png\n"
            "                  [--size WIDTH]\n"
            "Draw the exact section of a generated SVAM through a plane: material_1.stl (blue),\n"
            "material_2.stl (orange), inputs/component_<k>.stl (grey) and the outline\n"
            "inputs/outline.stl (dark line) of OUTDIR. x cuts are drawn in (y, z), y cuts in\n"
            "(x, z), z cuts in (x, y); the view is the bounding box of all meshes.\n"
            "  --plane AXIS=VALUE  x=, y= or z= a coordinate (repeatable); a vertex exactly on\n"
            "                      the plane counts as above it\n"
            "  -o OUT              .svg or .png; with several planes OUT's name gets the plane:\n"
            "                      -o cut.png --plane z=0 --plane x=1.5 writes cut_z0.png and\n"
            "                      cut_x1.5.png\n"
            "  --size WIDTH        picture width in pixels (default 1200; height from the view)\n"
            "Exit status: 0 done, 1 a section failed (open mesh, ...), 2 bad usage or a file\n"
            "cannot be read or written.\n");
}

int svam__cli_read_welded(svam_ctx *ctx, const char *path, svam_mesh *out)
{
    svam_mesh soup;
    svam_repair_options ro;
    svam_status st;
    memset(out, 0, sizeof *out);
    st = svam_io_read_mesh(ctx, path, NULL, &soup);
    if (st)
        return st;
    svam_repair_options_init(&ro);
    ro.flags = SVAM_REPAIR_WELD;
    st = svam_mesh_repair(ctx, &soup, &ro, out, NULL);
    svam_mesh_free(ctx, &soup);
    return st;
}

/* material_1, material_2, [components 1..], [outline]: welded, in that order. */
int svam__cli_read_outdir(svam_ctx *ctx, const char *dir, int with_components, svam_mesh *meshes,
                          size_t cap, size_t *n, size_t *n_components, int *has_outline)
{
    char path[4096];
    int k, st = 0;
    *n = *n_components = 0;
    *has_outline = 0;
    for (k = 1; k <= 2 && !st; k++) {
        snprintf(path, sizeof path, "%s/material_%d.stl", dir, k);
        st = svam__cli_read_welded(ctx, path, &meshes[(*n)++]);
    }
    for (k = 1; with_components && !st && *n + 1 < cap; k++) {
        snprintf(path, sizeof path, "%s/inputs/component_%d.stl", dir, k);
        if (access(path, F_OK))
            break;
        st = svam__cli_read_welded(ctx, path, &meshes[(*n)++]);
        ++*n_components;
    }
    snprintf(path, sizeof path, "%s/inputs/outline.stl", dir);
    if (!st && with_components && !access(path, F_OK)) {
        st = svam__cli_read_welded(ctx, path, &meshes[(*n)++]);
        *has_outline = 1;
    }
    if (st) {
        size_t i;
        for (i = 0; i < *n; i++)
            svam_mesh_free(ctx, &meshes[i]);
        *n = 0;
    }
    return st;
}

typedef struct plane {
    int axis;
    double value;
    const char *text; /* AXIS=VALUE as given: names the file */
} plane;

static int parse_plane(const char *s, plane *p)
{
    char *end;
    if (!s[0] || s[1] != '=' || !strchr("xyz", s[0]) || !s[2])
        return 0;
    p->axis = s[0] - 'x';
    p->value = strtod(s + 2, &end);
    p->text = s;
    return !*end && p->value == p->value && p->value - p->value == 0;
}

/* cut.png + z=1.5 → cut_z1.5.png */
static void plane_path(const char *out, const plane *p, char *buf, size_t cap)
{
    const char *dot = strrchr(out, '.');
    const char *slash = strrchr(out, '/');
    size_t stem = (dot && (!slash || dot > slash)) ? (size_t)(dot - out) : strlen(out);
    snprintf(buf, cap, "%.*s_%c%s%s", (int)stem, out, p->text[0], p->text + 2, out + stem);
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    size_t i;
    if (n < m)
        return 0;
    for (i = 0; i < m; i++) {
        char c = s[n - m + i];
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
        if (c != suffix[i])
            return 0;
    }
    return 1;
}

static int draw_planes(svam_ctx *ctx, const char *out, int png, const plane *planes,
                       int nplanes, const svam_render_layer *layers, size_t nl,
                       const svam_render_style *style)
{
    int i;
    for (i = 0; i < nplanes; i++) {
        char path[4096];
        svam_status st;
        if (nplanes == 1)
            snprintf(path, sizeof path, "%s", out);
        else
            plane_path(out, &planes[i], path, sizeof path);
        st = png ? svam_render_section_png(ctx, path, layers, nl, planes[i].axis, planes[i].value,
                                           style)
                 : svam_render_section_svg(ctx, path, layers, nl, planes[i].axis, planes[i].value,
                                           style);
        if (st) {
            fprintf(stderr, "svam slice: %s: %s\n", path, ctx->message);
            return st == SVAM_E_IO ? 2 : 1;
        }
    }
    return 0;
}

static int parse_slice_args(int argc, char **argv, const char **dir, const char **out,
                            plane *planes, int *nplanes, svam_render_style *style)
{
    int i;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            slice_usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            *out = argv[++i];
        } else if (!strcmp(argv[i], "--plane") && i + 1 < argc) {
            if (*nplanes == MAX_PLANES || !parse_plane(argv[++i], &planes[*nplanes])) {
                fprintf(stderr, "svam slice: --plane '%s' is not x=, y= or z= a finite number "
                                "(at most %d planes)\n", argv[i], MAX_PLANES);
                return 2;
            }
            ++*nplanes;
        } else if (!strcmp(argv[i], "--size") && i + 1 < argc) {
            char *end;
            long w = strtol(argv[++i], &end, 10);
            if (*end || w < 32 || w > 16384) {
                fprintf(stderr, "svam slice: --size '%s' is not a width in 32..16384\n", argv[i]);
                return 2;
            }
            style->width = (uint32_t)w;
        } else if (!*dir && argv[i][0] != '-') {
            *dir = argv[i];
        } else {
            fprintf(stderr, "svam slice: unexpected argument '%s' (try svam slice --help)\n",
                    argv[i]);
            return 2;
        }
    }
    if (!*dir || !*out || !*nplanes) {
        fprintf(stderr, "svam slice: needs OUTDIR, -o OUT and at least one --plane "
                        "(try svam slice --help)\n");
        return 2;
    }
    if (!ends_with(*out, ".svg") && !ends_with(*out, ".png")) {
        fprintf(stderr, "svam slice: -o '%s' must end in .svg or .png\n", *out);
        return 2;
    }
    return -1;
}

int svam_cli_slice(int argc, char **argv)
{
    const char *dir = NULL, *out = NULL;
    plane planes[MAX_PLANES];
    int nplanes = 0, rc, has_outline;
    svam_render_style style;
    svam_mesh meshes[MAX_MESHES];
    svam_render_layer layers[MAX_MESHES];
    size_t n, ncomp, i;
    svam_ctx ctx;
    svam_render_style_init(&style);
    rc = parse_slice_args(argc, argv, &dir, &out, planes, &nplanes, &style);
    if (rc >= 0)
        return rc;
    svam_ctx_init(&ctx);
    if (svam__cli_read_outdir(&ctx, dir, 1, meshes, MAX_MESHES, &n, &ncomp, &has_outline)) {
        fprintf(stderr, "svam slice: %s\n", ctx.message);
        return 2;
    }
    memset(layers, 0, sizeof layers);
    for (i = 0; i < n; i++) {
        layers[i].mesh = &meshes[i];
        layers[i].rgb = i == 0 ? SVAM_RENDER_RGB_MATERIAL_1
                      : i == 1 ? SVAM_RENDER_RGB_MATERIAL_2 : SVAM_RENDER_RGB_COMPONENT;
        layers[i].name = i == 0 ? "material_1" : i == 1 ? "material_2" : "component";
    }
    if (has_outline) {
        layers[n - 1].rgb = SVAM_RENDER_RGB_OUTLINE;
        layers[n - 1].outline = 1;
        layers[n - 1].name = "outline";
    }
    rc = draw_planes(&ctx, out, ends_with(out, ".png"), planes, nplanes, layers, n, &style);
    for (i = 0; i < n; i++)
        svam_mesh_free(&ctx, &meshes[i]);
    return rc;
}
