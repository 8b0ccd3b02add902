/* cli/cmd_export.c — `svam export OUTDIR -o circuit.3mf [--with-components]`: one 3MF
 * object whose parts are the two materials (extruders 1 and 2) and optionally the
 * components (extruder 3), for a multi-extruder slicer.
 * Based on: svam/io.h (svam_io_write_3mf, PrusaSlicer's Slic3r_PE_model.config). */
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/render.h"
#include <stdio.h>
#include <string.h>

int svam_cli_export(int argc, char **argv);
int svam__cli_read_outdir(svam_ctx *ctx, const char *dir, int with_components, svam_mesh *meshes,
                          size_t cap, size_t *n, size_t *n_components, int *has_outline);

#define MAX_PARTS 260

static void export_usage(FILE *f)
{
    fprintf(f,
            "usage: svam export OUTDIR -o OUT.3mf [--with-components]\n"
            "Write a generated SVAM (OUTDIR/material_1.stl, material_2.stl) as ONE 3MF object\n"
            "with two parts: material_1 on extruder 1, material_2 on extruder 2, printed in\n"
            "place by a two-extruder printer (PrusaSlicer reads the extruders).\n"
            "  -o OUT.3mf          the package to write\n"
            "  --with-components   add OUTDIR/inputs/component_<k>.stl as parts on extruder 3\n"
            "Exit status: 0 done, 2 bad usage or a file cannot be read or written.\n");
}

static int write_package(svam_ctx *ctx, const char *out, svam_mesh *meshes, size_t ncomp)
{
    svam_3mf_part parts[MAX_PARTS];
    char names[MAX_PARTS][32];
    size_t i;
    memset(parts, 0, sizeof parts);
    for (i = 0; i < 2 + ncomp; i++) {
        parts[i].mesh = &meshes[i];
        if (i < 2)
            snprintf(names[i], sizeof names[i], "material_%d", (int)i + 1);
        else
            snprintf(names[i], sizeof names[i], "component_%d", (int)(i - 1));
        parts[i].name = names[i];
        parts[i].extruder = i < 2 ? (int)i + 1 : 3;
        parts[i].rgb = i == 0 ? SVAM_RENDER_RGB_MATERIAL_1
                     : i == 1 ? SVAM_RENDER_RGB_MATERIAL_2 : SVAM_RENDER_RGB_COMPONENT;
    }
    if (svam_io_write_3mf(ctx, out, "svam", parts, 2 + ncomp)) {
        fprintf(stderr, "svam export: %s: %s\n", out, ctx->message);
        return 2;
    }
    return 0;
}

int svam_cli_export(int argc, char **argv)
{
    const char *dir = NULL, *out = NULL;
    int with_components = 0, i, rc, has_outline;
    svam_mesh meshes[MAX_PARTS];
    size_t n, ncomp, k;
    svam_ctx ctx;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            export_usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--with-components")) {
            with_components = 1;
        } else if (!dir && argv[i][0] != '-') {
            dir = argv[i];
        } else {
            fprintf(stderr, "svam export: unexpected argument '%s' (try svam export --help)\n",
                    argv[i]);
            return 2;
        }
    }
    if (!dir || !out) {
        fprintf(stderr, "svam export: needs OUTDIR and -o OUT.3mf (try svam export --help)\n");
        return 2;
    }
    svam_ctx_init(&ctx);
    if (svam__cli_read_outdir(&ctx, dir, with_components, meshes, MAX_PARTS, &n, &ncomp,
                              &has_outline)) {
        fprintf(stderr, "svam export: %s\n", ctx.message);
        return 2;
    }
    rc = write_package(&ctx, out, meshes, ncomp);
    for (k = 0; k < n; k++)
        svam_mesh_free(&ctx, &meshes[k]);
    return rc;
}
