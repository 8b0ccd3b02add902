/* cli/cmd_slice.c — `svam slice OUTDIR --plane z=0 -o cut.svg|cut.png`: pictures of exact
 * plane sections of a generated SVAM (material 1, material 2, components, outline).
 * Based on: svam/render.h (edge-keyed exact sections, scanline fill). */
#define _XOPEN_SOURCE 700
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/render.h"
#include <math.h>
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
            "                  [--size WIDTH] [--colour material|layer]\n"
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
            "  --colour layer      colour each band by its layer index, counted outward from\n"
            "                      the components in this section: 0 = the material-1 band\n"
            "                      touching a component, then each band across an interface\n"
            "                      one more (material 1 even, blue; material 2 odd, orange;\n"
            "                      each lighter to darker outward). A band the section cuts\n"
            "                      off from every component (by the outline) keeps the plain\n"
            "                      material colour. Prints one legend line per picture; SVG\n"
            "                      paths are material_<m>_<index>. --colour material\n"
            "                      (default): one colour per material\n"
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

/* Sequential palettes, lighter to darker outward: material 1's bands 0, 2, 4, ... and
 * material 2's 1, 3, 5, ... each from LIGHT to DARK (none passes through the plain
 * material colour, which marks bands of unknown index). */
#define LAYER_1_LIGHT 0xA9C4F5u
#define LAYER_1_DARK 0x0A2A78u
#define LAYER_2_LIGHT 0xFCD3A1u
#define LAYER_2_DARK 0x8A3C00u
/* A material-1 section within this fraction of the view's diagonal from a component's
 * section touches it (the meshes are float32: their surfaces agree to about 1e-7). */
#define TOUCH_EPS 1e-5
/* Bands of a larger index keep the plain material colour. */
#define MAX_LAYER_INDEX 2047

static uint32_t mix_rgb(uint32_t a, uint32_t b, double t)
{
    uint32_t c = 0;
    int s;
    for (s = 0; s <= 16; s += 8) {
        double x = (double)((a >> s) & 255u) * (1 - t) + (double)((b >> s) & 255u) * t;
        c |= (uint32_t)(x + 0.5) << s;
    }
    return c;
}

/* The sections of one plane and the loop groups and colours of the two materials. */
typedef struct band_colours {
    svam_polygons sec[MAX_MESHES];
    int32_t *group[2];
    uint32_t rgb[2][MAX_LAYER_INDEX + 1];
} band_colours;

/* Colour layers[0], layers[1] (the materials; then ncomp components) by layer index for
 * plane pl: group = the index, its colour its material's shade index / 2, arrays in bc (band_colours_free
 * releases them); *top = the largest index found, *unknown = loops of unknown index. */
static svam_status colour_bands(svam_ctx *ctx, svam_render_layer *layers, size_t nl, size_t ncomp,
                                int nlayers, const plane *pl, band_colours *bc, int *top,
                                size_t *unknown)
{
    double b[6], all[6] = {0, 0, 0, 0, 0, 0}, diag = 0;
    size_t i, k;
    int m, shades[2];
    svam_status st = SVAM_OK;
    memset(bc, 0, sizeof *bc);
    for (i = 0; i < 2 + ncomp && !st; i++)
        st = svam_render_section(ctx, layers[i].mesh, pl->axis, pl->value, &bc->sec[i]);
    for (m = 0; m < 2 && !st; m++) {
        bc->group[m] = (int32_t *)calloc(bc->sec[m].nloops + 1, sizeof *bc->group[m]);
        if (!bc->group[m])
            st = SVAM_E_NOMEM;
    }
    if (st)
        return st;
    for (i = 0; i < nl; i++) { /* the diagonal of all meshes' box */
        svam_mesh_bbox(layers[i].mesh, b);
        for (k = 0; k < 3; k++) {
            all[k] = !i || b[k] < all[k] ? b[k] : all[k];
            all[k + 3] = !i || b[k + 3] > all[k + 3] ? b[k + 3] : all[k + 3];
        }
    }
    for (k = 0; k < 3; k++)
        diag += (all[k + 3] - all[k]) * (all[k + 3] - all[k]);
    st = svam_render_layer_index(ctx, &bc->sec[0], &bc->sec[1], bc->sec + 2, ncomp,
                                 TOUCH_EPS * sqrt(diag), nlayers - 1, bc->group[0], bc->group[1]);
    if (st)
        return st;
    *top = -1, *unknown = 0;
    for (m = 0; m < 2; m++)
        for (k = 0; k < bc->sec[m].nloops; k++) {
            if (bc->group[m][k] > MAX_LAYER_INDEX || bc->group[m][k] % 2 != m) /* not this material's */
                bc->group[m][k] = -1;
            if (bc->group[m][k] < 0)
                ++*unknown;
            else
                *top = bc->group[m][k] > *top ? bc->group[m][k] : *top;
        }
    for (m = 0; m < 2; m++) { /* group = layer index; its colour the shade index / 2 */
        shades[m] = *top < m ? 0 : (*top - m) / 2 + 1;
        for (k = (size_t)m; (int)k <= *top; k += 2)
            bc->rgb[m][k] = mix_rgb(m ? LAYER_2_LIGHT : LAYER_1_LIGHT, m ? LAYER_2_DARK : LAYER_1_DARK,
                                    shades[m] > 1 ? (double)(k / 2) / (shades[m] - 1) : 0);
        layers[m].loop_group = bc->group[m];
        layers[m].group_rgb = bc->rgb[m];
        layers[m].ngroups = (size_t)(*top + 1);
    }
    return SVAM_OK;
}

static void band_colours_free(svam_ctx *ctx, band_colours *bc, svam_render_layer *layers)
{
    size_t i;
    for (i = 0; i < MAX_MESHES; i++)
        svam_polygons_free(ctx, &bc->sec[i]);
    free(bc->group[0]);
    free(bc->group[1]);
    layers[0].loop_group = layers[1].loop_group = NULL;
    layers[0].ngroups = layers[1].ngroups = 0;
}

/* The number of layers of OUTDIR's report.json ("layers_used"), 0 when not found. */
static int report_layers(const char *dir)
{
    char path[4096], line[512];
    FILE *f;
    int n = 0;
    snprintf(path, sizeof path, "%s/report.json", dir);
    f = fopen(path, "r");
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, " \"layers_used\": %d", &n) == 1)
            break;
    if (f)
        fclose(f);
    return n > 0 ? n : 0;
}

static int draw_planes(svam_ctx *ctx, const char *out, int png, const plane *planes,
                       int nplanes, svam_render_layer *layers, size_t nl, size_t ncomp,
                       int by_layer, int nlayers, const svam_render_style *style)
{
    int i;
    for (i = 0; i < nplanes; i++) {
        char path[4096];
        svam_status st = SVAM_OK;
        band_colours *bc = NULL;
        if (nplanes == 1)
            snprintf(path, sizeof path, "%s", out);
        else
            plane_path(out, &planes[i], path, sizeof path);
        if (by_layer) {
            int top;
            size_t unknown;
            bc = (band_colours *)malloc(sizeof *bc);
            st = bc ? colour_bands(ctx, layers, nl, ncomp, nlayers, &planes[i], bc, &top, &unknown)
                    : SVAM_E_NOMEM;
            if (!st)
                printf("%s: %s: layers 0..%d, material 1 (blue) even, material 2 (orange) odd, "
                       "lighter to darker outward; %lu loops of unknown layer\n", path,
                       planes[i].text, top, (unsigned long)unknown);
        }
        if (!st)
            st = png ? svam_render_section_png(ctx, path, layers, nl, planes[i].axis,
                                               planes[i].value, style)
                     : svam_render_section_svg(ctx, path, layers, nl, planes[i].axis,
                                               planes[i].value, style);
        if (bc)
            band_colours_free(ctx, bc, layers);
        free(bc);
        if (st == SVAM_E_NOMEM && !ctx->message[0])
            snprintf(ctx->message, sizeof ctx->message, "out of memory (layer colours)");
        if (st) {
            fprintf(stderr, "svam slice: %s: %s\n", path, ctx->message);
            return st == SVAM_E_IO ? 2 : 1;
        }
    }
    return 0;
}

static int parse_slice_args(int argc, char **argv, const char **dir, const char **out,
                            plane *planes, int *nplanes, svam_render_style *style, int *by_layer)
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
        } else if ((!strcmp(argv[i], "--colour") || !strcmp(argv[i], "--color")) && i + 1 < argc) {
            ++i;
            if (strcmp(argv[i], "layer") && strcmp(argv[i], "material")) {
                fprintf(stderr, "svam slice: --colour '%s' is not material or layer\n", argv[i]);
                return 2;
            }
            *by_layer = !strcmp(argv[i], "layer");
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
    int nplanes = 0, rc, has_outline, by_layer = 0;
    svam_render_style style;
    svam_mesh meshes[MAX_MESHES];
    svam_render_layer layers[MAX_MESHES];
    size_t n, ncomp, i;
    svam_ctx ctx;
    svam_render_style_init(&style);
    rc = parse_slice_args(argc, argv, &dir, &out, planes, &nplanes, &style, &by_layer);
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
    rc = draw_planes(&ctx, out, ends_with(out, ".png"), planes, nplanes, layers, n, ncomp, by_layer,
                     by_layer ? report_layers(dir) : 0, &style);
    for (i = 0; i < n; i++)
        svam_mesh_free(&ctx, &meshes[i]);
    return rc;
}
