/* cli/cmd_cells.c — `svam cells`: the Voronoi cell of each component, as meshes and JSON.
 * Based on: svam_voronoi_cells of svam/voronoi.h. */
#define _XOPEN_SOURCE 700
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/voronoi.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include "cli_util.h"

int svam_cli_cells(int argc, char **argv);

static void cells_usage(FILE *f)
{
    fprintf(f,
            "usage: svam cells [--spacing H] [--box-scale K] [--max-sites N] COMPONENT... -o DIR\n"
            "Sample every component surface, compute the exact Delaunay tetrahedralization of\n"
            "the samples and write the Voronoi cell of each component (the union of its\n"
            "samples' cells, clipped to the bounding box; the cells partition the box):\n"
            "  DIR/cell_<i>.stl   closed outward mesh of component i's cell\n"
            "  DIR/cells.json     box, spacing, sites, Delaunay tets, time, per cell volume\n"
            "                     and triangle count\n"
            "  --spacing H     largest gap between samples (default: automatic, a third of\n"
            "                  the closest approach between two components)\n"
            "  --box-scale K   box side = K x the largest distance between component\n"
            "                  bounding-box centres (default 5)\n"
            "  --max-sites N   refuse samplings with more sites (default 4000000)\n"
            "Every cell is checked exactly (closed, manifold, oriented, outward, no degenerate\n"
            "or duplicate triangle, no self-intersection) in doubles and again after rounding\n"
            "to float32 (what the STL files hold), the same check as svam generate's outputs;\n"
            "nothing is written unless every cell passes.\n"
            "Exit status: 0 written, 1 the cells cannot be built or one is not a valid solid\n"
            "(the message says which and why), 2 bad usage or a file cannot be read or written.\n");
}

static int parse_pos(const char *s, double *v)
{
    char *end;
    double x = strtod(s, &end);
    if (end == s || *end || !(x > 0) || !isfinite(x))
        return 0;
    *v = x;
    return 1;
}

static double seconds_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void write_json(FILE *f, const svam_cells *c, char **files, double secs)
{
    size_t i;
    fprintf(f, "{\n  \"box\": [%.17g, %.17g, %.17g, %.17g, %.17g, %.17g],\n", c->box[0],
            c->box[1], c->box[2], c->box[3], c->box[4], c->box[5]);
    fprintf(f, "  \"spacing\": %.17g,\n  \"sites\": %zu,\n  \"delaunay_tets\": %zu,\n",
            c->spacing, c->nsites, c->ntets);
    fprintf(f, "  \"seconds\": %.4f,\n  \"interface_triangles\": %zu,\n  \"cells\": [\n", secs,
            c->nt);
    for (i = 0; i < c->ncomp; i++) {
        size_t j, sites = 0;
        for (j = 0; j < c->nsites; j++)
            sites += c->site_label[j] == (int32_t)i;
        fprintf(f, "    {\"component\": ");
        svam_cli_json_string(f, files[i]);
        fprintf(f, ", \"sites\": %zu, \"volume\": %.17g, \"triangles\": %u}%s\n", sites,
                c->cell_volume[i], (unsigned)(c->cell_first[i + 1] - c->cell_first[i]),
                i + 1 < c->ncomp ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
}

/* The cells as they will be written: extracted, checked exactly like generate's outputs
 * (svam_mesh_diagnose with the self-intersection test) in doubles, rounded together to
 * float32 (what binary STL stores; shared walls stay shared) and checked again. Returns
 * the exit status: 1 (message printed, *out NULL) when a cell is not a valid solid. */
static int checked_cells(svam_ctx *ctx, const svam_cells *cells, char **files, size_t n,
                         svam_mesh **out)
{
    svam_mesh *m = calloc(n, sizeof *m);
    svam_status st = SVAM_OK;
    size_t i;
    int pass, rc = 0;
    *out = NULL;
    if (!m)
        return 2;
    for (i = 0; i < n && !st; i++)
        st = svam_cells_extract(ctx, cells, i, &m[i]);
    if (st) {
        fprintf(stderr, "svam cells: %s\n", ctx->message);
        rc = 1;
    }
    for (pass = 0; pass < 2 && !rc; pass++) {
        if (pass == 1 && (st = svam_mesh_round_float32(ctx, m, n, NULL)) != SVAM_OK) {
            fprintf(stderr, "svam cells: rounding the cells to float32: %s (nothing written)\n",
                    ctx->message);
            rc = 1;
        }
        for (i = 0; i < n && !rc; i++) {
            svam_mesh_report r;
            char what[200];
            if ((st = svam_mesh_diagnose(ctx, &m[i], NULL, &r)) != SVAM_OK) {
                fprintf(stderr, "svam cells: checking the cell of %s: %s\n", files[i],
                        ctx->message);
                rc = st == SVAM_E_NOMEM ? 2 : 1;
            } else if (!svam_mesh_report_is_solid(&r)) {
                svam_mesh_report_describe(&r, what, sizeof what);
                fprintf(stderr,
                        "svam cells: the cell of component %zu (%s) is not a valid solid%s: %s "
                        "(nothing written; please report this input)\n",
                        i, files[i], pass ? " after rounding to float32" : "", what);
                rc = 1;
            }
        }
    }
    if (rc) {
        for (i = 0; i < n; i++)
            svam_mesh_free(ctx, &m[i]);
        free(m);
        return rc;
    }
    *out = m;
    return 0;
}

/* Every cell_<i>.stl and cells.json, all or none (one transaction). */
static int write_cells(svam_ctx *ctx, const char *dir, const svam_cells *cells,
                       const svam_mesh *m, char **files, size_t n, double secs)
{
    char path[4096], *json = NULL;
    size_t i, json_len = 0;
    svam_io_txn *t = NULL;
    svam_io_writer *w;
    svam_status st;
    FILE *f;
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) {
        fprintf(stderr, "svam cells: cannot create %s: %s\n", dir, strerror(errno));
        return 2;
    }
    f = open_memstream(&json, &json_len);
    if (!f)
        return 2;
    write_json(f, cells, files, secs);
    if (fclose(f) != 0) {
        free(json);
        return 2;
    }
    st = svam_io_txn_begin(ctx, NULL, &t);
    for (i = 0; i < n && !st; i++) {
        snprintf(path, sizeof path, "%s/cell_%zu.stl", dir, i);
        if (!(st = svam_io_txn_add(t, path, &w)))
            st = svam_io_write_mesh_to(w, &m[i], SVAM_FORMAT_STL_BINARY);
    }
    snprintf(path, sizeof path, "%s/cells.json", dir);
    if (!st && !(st = svam_io_txn_add(t, path, &w)))
        st = svam_io_write(w, json, json_len);
    free(json);
    if (!st)
        st = svam_io_txn_commit(t);
    else
        svam_io_txn_abort(t);
    if (st) {
        fprintf(stderr, "svam cells: %s\n", ctx->message);
        return 2;
    }
    return 0;
}

int svam_cli_cells(int argc, char **argv)
{
    svam_cells_options o;
    svam_ctx ctx;
    svam_cells cells;
    svam_mesh *comp = NULL, *out = NULL;
    char **files = NULL;
    const char *dir = NULL;
    size_t n = 0, i;
    int k, rc = 0;
    double t0;
    svam_status st;
    svam_cells_options_init(&o);
    svam_ctx_init(&ctx);
    files = calloc((size_t)argc + 1, sizeof *files);
    if (!files)
        return 2;
    for (k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--help") || !strcmp(argv[k], "-h")) {
            cells_usage(stdout);
            free(files);
            return 0;
        } else if (!strcmp(argv[k], "--spacing") && k + 1 < argc) {
            if (!parse_pos(argv[++k], &o.spacing))
                goto usage;
        } else if (!strcmp(argv[k], "--box-scale") && k + 1 < argc) {
            if (!parse_pos(argv[++k], &o.box_scale))
                goto usage;
        } else if (!strcmp(argv[k], "--max-sites") && k + 1 < argc) {
            double v;
            if (!parse_pos(argv[++k], &v))
                goto usage;
            o.max_sites = (size_t)v;
        } else if (!strcmp(argv[k], "-o") && k + 1 < argc) {
            dir = argv[++k];
        } else if (argv[k][0] == '-' && argv[k][1]) {
            goto usage;
        } else {
            files[n++] = argv[k];
        }
    }
    if (!dir || n == 0)
        goto usage;
    comp = calloc(n, sizeof *comp);
    if (!comp) {
        free(files);
        return 2;
    }
    for (i = 0; i < n; i++) {
        if ((st = svam_io_read_mesh(&ctx, files[i], NULL, &comp[i])) != SVAM_OK) {
            fprintf(stderr, "svam cells: %s\n", ctx.message);
            rc = 2;
            goto done;
        }
    }
    t0 = seconds_now();
    o.names = (const char *const *)files; /* the messages name the files */
    st = svam_voronoi_cells(&ctx, comp, n, &o, &cells);
    if (st) {
        fprintf(stderr, "svam cells: %s\n", ctx.message);
        for (i = 0; i < n; i++) /* the library numbers components; say which file is which */
            fprintf(stderr, "  component %zu = %s\n", i + 1, files[i]);
        rc = 1;
        goto done;
    }
    rc = checked_cells(&ctx, &cells, files, n, &out);
    if (!rc)
        rc = write_cells(&ctx, dir, &cells, out, files, n, seconds_now() - t0);
    if (!rc)
        printf("svam cells: %zu cells, %zu sites, spacing %g, written to %s\n", n, cells.nsites,
               cells.spacing, dir);
    if (out) {
        for (i = 0; i < n; i++)
            svam_mesh_free(&ctx, &out[i]);
        free(out);
    }
    svam_cells_free(&ctx, &cells);
done:
    for (i = 0; i < n; i++)
        svam_mesh_free(&ctx, &comp[i]);
    free(comp);
    free(files);
    return rc;
usage:
    cells_usage(stderr);
    free(files);
    return 2;
}
