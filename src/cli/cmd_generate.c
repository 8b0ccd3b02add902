/* cli/cmd_generate.c — `svam generate` and `svam demo`: run the pipeline on files (or on
 * the built-in demo circuit) and write the material meshes and the report, all or
 * nothing. */
#define _XOPEN_SOURCE 700
#include "svam/svam.h"
#include "cli_util.h"
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int svam_cli_generate(int argc, char **argv);

/* Exit codes (documented in --help). */
enum {
    EXIT_OK = 0,
    EXIT_GENERATE_FAILED = 1, /* inputs read, but svam could not build the SVAM */
    EXIT_USAGE = 2,           /* bad option, unreadable input */
    EXIT_WRITE_FAILED = 3,    /* outputs could not be written (nothing was) */
    EXIT_INTERNAL = 4,        /* a bug: an invariant check failed */
    EXIT_CANCELLED = 130      /* interrupted (SIGINT) */
};

static void usage(FILE *out)
{
    fprintf(out,
        "usage: svam generate [options] [--shape OUTLINE] COMPONENT... -o OUTDIR\n"
        "       svam generate -o OUTDIR          (no inputs: the built-in demo circuit)\n"
        "       svam demo [-o OUTDIR]            (the same; OUTDIR defaults to svam-demo)\n"
        "\n"
        "Fills the space between the components with N alternating layers of two\n"
        "dielectrics that wrap every component and meet between them, clipped to the\n"
        "outline, and writes OUTDIR/material_1.stl, OUTDIR/material_2.stl and\n"
        "OUTDIR/report.json and a section picture OUTDIR/section_z.png (all or nothing;\n"
        "earlier files are replaced only on success).\n"
        "Inputs are STL (binary or ASCII), OBJ or VRML 2.0 (.wrl) meshes, closed and\n"
        "outward, in mm (KiCad's .wrl models are in 0.1 inch: scale them by 2.54 first).\n"
        "\n"
        "options:\n"
        "  --shape FILE      the circuit's outline (shapefile); the layers are clipped to it.\n"
        "                    Without it the result fills the whole bounding box.\n"
        "  -o, --output DIR  output directory (created if missing)\n"
        "  --layers N        number of layers, 1..1000 (default 8)\n"
        "  --fill F          fill factor of material 1 in each period, 0<F<1 (default 0.5)\n"
        "  --eps1 E          relative permittivity of material 1, the layer touching each\n"
        "                    component (default 10)\n"
        "  --eps2 E          relative permittivity of material 2 (default 2.5)\n"
        "  --box-scale K     bounding box side / largest distance between components (5)\n"
        "  --spacing H       surface sampling spacing for the Voronoi cells, mm (0 = auto)\n"
        "  --mesh-size H     largest tets: regular of edge 4 H, mm (near the components\n"
        "                    the tets follow their triangles; 0 = edge box side / 12)\n"
        "  --quality Q       TetGen radius-edge bound, 0 or >= 1.2 (default 1.6)\n");
    fprintf(out, /* in parts: C99 compilers need only take strings of 4095 characters */
        "  --tolerance MM    how far an interface inside the outline may lie from the\n"
        "                    converged field's (estimated; the tet mesh is refined there\n"
        "                    until it holds; 0 = one mesh, no estimate; default 0.1)\n"
        "  --tol T           relative residual of the Laplace solve (default 1e-8)\n"
        "  --levels RULE     equal (default): in each cell the interfaces are level sets\n"
        "                    of u placed for layers of equal mean thickness inside the\n"
        "                    outline; field: the levels u = k/N (thin near components)\n"
        "  --min-wall W      thinnest printable layer, mm (default 0.4): a warning, and\n"
        "                    with --frequency and no --layers a hard floor (exit 1)\n"
        "  --frequency HZ    design frequency. Without --layers it sets N: the fewest\n"
        "                    layers whose thickest (p95) holds the quarter wave\n"
        "                    c0/(4 f sqrt(eps_max)) inside the outline (exit 1 with the\n"
        "                    numbers when that breaks the min wall); with --layers it is\n"
        "                    checked against the f_c the layers hold to\n"
        "  --max-tets N      stop with an error beyond N tetrahedra (default 20000000)\n"
        "  --max-seconds S   stop with an error (exit 1) when the generation has taken\n"
        "                    longer than S seconds of wall time (default 0: no limit;\n"
        "                    TetGen alone is still stopped after 900 s)\n"
        "  --max-memory MB   refuse (exit 1) before a stage whose estimated memory would\n"
        "                    exceed MB MiB; TetGen is held to it too (default 0: none)\n"
        "  --format FMT      stl (default), obj (material_*.obj as well: exact doubles) or\n"
        "                    3mf (circuit.3mf as well: one object, material 1 on extruder\n"
        "                    1 and material 2 on extruder 2, for a two-extruder printer)\n"
        "  --vtk FILE        also write the tet mesh with u, |grad u| and the cell id (VTK)\n"
        "  --no-check        skip the exact final check of the material solids\n"
        "  --repair LIST     repair components that are not valid solids first, with the\n"
        "                    repairs of svam check --repair (e.g. all, or weld=auto,union);\n"
        "                    report.json's warnings say what was done to each\n"
        "  --doubles         keep the solids' exact double coordinates (for --format obj);\n"
        "                    by default they are rounded to float32, what binary STL\n"
        "                    stores, and checked again, so the STL files are valid too\n"
        "  -q, --quiet       print nothing but errors\n"
        "  -v, --verbose     print the report summary and per-stage times\n"
        "  -h, --help        this text\n"
        "\n"
        "exit status: 0 success; 1 the inputs could not be turned into an SVAM (the message\n"
        "says which component and why) or a --max-seconds / --max-memory limit was\n"
        "reached; 2 bad option or unreadable input; 3 an output could not be written\n"
        "(nothing was); 4 internal error (please report); 130 interrupted.\n");
}

typedef struct cli_state {
    int quiet, verbose, tty;
    double last_fraction;
    const char *last_stage;
} cli_state;

static volatile sig_atomic_t interrupted = 0;

static void on_sigint(int sig)
{
    (void)sig;
    interrupted = 1;
}

static int progress_cb(void *user, const char *stage, double fraction)
{
    cli_state *s = (cli_state *)user;
    if (s->tty && !s->quiet) {
        int filled = (int)(fraction * 30 + 0.5), i;
        fprintf(stderr, "\r  %-9s [", stage);
        for (i = 0; i < 30; i++)
            fputc(i < filled ? '#' : '.', stderr);
        fprintf(stderr, "] %3d%%", (int)(fraction * 100 + 0.5));
        fflush(stderr);
    }
    s->last_stage = stage;
    s->last_fraction = fraction;
    return interrupted != 0;
}

static void log_cb(void *user, int level, const char *text)
{
    cli_state *s = (cli_state *)user;
    if (!s->quiet && (s->verbose || level > 0))
        fprintf(stderr, "%s%s\n", level > 0 ? "warning: " : "", text);
}

static int parse_double(const char *opt, const char *s, double *out)
{
    char *end;
    double v;
    if (!s)
        return 0; /* the caller says "needs a value" */
    errno = 0;
    v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v)) {
        fprintf(stderr, "svam generate: %s wants a finite number, not '%s'\n", opt, s);
        return 0;
    }
    *out = v;
    return 1;
}

static int parse_int(const char *opt, const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    if (!s)
        return 0; /* the caller says "needs a value" */
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < lo || v > hi) {
        fprintf(stderr, "svam generate: %s wants a whole number from %ld to %ld, not '%s'\n",
                opt, lo, hi, s);
        return 0;
    }
    *out = v;
    return 1;
}

static int exit_code_for(svam_status st)
{
    switch (st) {
    case SVAM_OK: return EXIT_OK;
    case SVAM_E_IO: return EXIT_WRITE_FAILED;
    case SVAM_E_CANCELLED: return EXIT_CANCELLED;
    case SVAM_E_INTERNAL: return EXIT_INTERNAL;
    case SVAM_E_INVALID_ARG: return EXIT_USAGE;
    default: return EXIT_GENERATE_FAILED;
    }
}

/* mkdir -p: the directory and its missing parents. */
static int make_dir(const char *path)
{
    char buf[4096];
    struct stat sb;
    size_t i, n = strlen(path);
    if (n == 0 || n >= sizeof buf) {
        fprintf(stderr, "svam generate: bad output directory name\n");
        return 0;
    }
    memcpy(buf, path, n + 1);
    for (i = 1; i <= n; i++) {
        if (buf[i] != '/' && buf[i] != '\0')
            continue;
        buf[i] = '\0';
        if (mkdir(buf, 0777) != 0 && !(errno == EEXIST && stat(buf, &sb) == 0 && S_ISDIR(sb.st_mode))) {
            if (errno == EEXIST)
                fprintf(stderr, "svam generate: cannot create directory %s: %s exists and is not a "
                        "directory\n", path, buf);
            else
                fprintf(stderr, "svam generate: cannot create directory %s: %s\n", buf, strerror(errno));
            return 0;
        }
        buf[i] = i < n ? '/' : '\0';
    }
    return 1;
}

typedef struct inputs {
    svam_mesh *meshes;
    svam_input *list;
    size_t n;
    svam_mesh outline;
    int has_outline;
    int demo;
} inputs;

static void inputs_free(svam_ctx *ctx, inputs *in)
{
    size_t i;
    for (i = 0; i < in->n; i++)
        svam_mesh_free(ctx, &in->meshes[i]);
    if (in->demo)
        svam_free(ctx, in->meshes);
    else
        free(in->meshes);
    free(in->list);
    svam_mesh_free(ctx, &in->outline);
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

static int load_inputs(svam_ctx *ctx, char **files, size_t nfiles, const char *shape,
                       inputs *in)
{
    size_t i;
    memset(in, 0, sizeof *in);
    if (nfiles == 0) {
        const char *const *names;
        if (svam_demo_circuit(ctx, &in->meshes, &names, &in->n, &in->outline)) {
            fprintf(stderr, "svam generate: %s\n", ctx->message);
            return 0;
        }
        in->demo = 1;
        in->has_outline = 1;
        in->list = (svam_input *)calloc(in->n, sizeof *in->list);
        if (!in->list)
            return 0;
        for (i = 0; i < in->n; i++)
            in->list[i].mesh = &in->meshes[i], in->list[i].name = names[i];
        return 1;
    }
    in->meshes = (svam_mesh *)calloc(nfiles, sizeof *in->meshes);
    in->list = (svam_input *)calloc(nfiles, sizeof *in->list);
    if (!in->meshes || !in->list) {
        fprintf(stderr, "svam generate: out of memory\n");
        return 0;
    }
    for (i = 0; i < nfiles; i++) {
        if (svam_io_read_mesh(ctx, files[i], NULL, &in->meshes[i])) {
            fprintf(stderr, "svam generate: component %lu: %s\n", (unsigned long)i + 1,
                    ctx->message);
            in->n = i;
            return 0;
        }
        in->n = i + 1;
        in->list[i].mesh = &in->meshes[i];
        in->list[i].name = base_name(files[i]);
    }
    if (shape) {
        if (svam_io_read_mesh(ctx, shape, NULL, &in->outline)) {
            fprintf(stderr, "svam generate: outline: %s\n", ctx->message);
            return 0;
        }
        in->has_outline = 1;
    }
    return 1;
}

/* STL meshes from files are unwelded triangle soups: weld them exactly first so the
 * mesh checks see the surface, and say so in one line when anything was welded. */
static int weld_inputs(svam_ctx *ctx, inputs *in)
{
    svam_repair_options ro;
    svam_repair_report rr;
    size_t i, welded = 0, unused = 0, meshes = 0;
    svam_repair_options_init(&ro);
    ro.flags = SVAM_REPAIR_WELD | SVAM_REPAIR_UNREFERENCED;
    for (i = 0; i <= in->n; i++) {
        svam_mesh *m = i < in->n ? &in->meshes[i] : &in->outline;
        svam_mesh fixed;
        if (i == in->n && !in->has_outline)
            break;
        if (svam_mesh_repair(ctx, m, &ro, &fixed, &rr)) {
            fprintf(stderr, "svam generate: %s: %s\n",
                    i < in->n ? in->list[i].name : "outline", ctx->message);
            return 0;
        }
        svam_mesh_free(ctx, m);
        *m = fixed;
        welded += rr.vertices_welded;
        unused += rr.unreferenced_removed;
        meshes += rr.vertices_welded || rr.unreferenced_removed;
    }
    if ((welded || unused) && ctx->log) {
        char text[200];
        snprintf(text, sizeof text, "inputs: welded %lu coincident vertices and dropped %lu "
                 "unused ones in %lu meshes", (unsigned long)welded, (unsigned long)unused,
                 (unsigned long)meshes);
        ctx->log(ctx->log_user, 0, text);
    }
    return 1;
}

static int write_demo_inputs(svam_ctx *ctx, const char *outdir, const inputs *in)
{
    char path[4096];
    size_t i;
    snprintf(path, sizeof path, "%s/inputs", outdir);
    if (!make_dir(path))
        return 0;
    for (i = 0; i < in->n; i++) {
        snprintf(path, sizeof path, "%s/inputs/component_%lu.stl", outdir, (unsigned long)i + 1);
        if (svam_io_write_mesh(ctx, path, &in->meshes[i], SVAM_FORMAT_STL_BINARY)) {
            fprintf(stderr, "svam generate: %s\n", ctx->message);
            return 0;
        }
    }
    snprintf(path, sizeof path, "%s/inputs/outline.stl", outdir);
    if (svam_io_write_mesh(ctx, path, &in->outline, SVAM_FORMAT_STL_BINARY)) {
        fprintf(stderr, "svam generate: %s\n", ctx->message);
        return 0;
    }
    return 1;
}

static svam_status write_vtk(svam_ctx *ctx, svam_io_txn *txn, const char *path,
                             const svam_result *res)
{
    svam_io_writer *w;
    svam_vtk_field pf, cf[2];
    double *grad = NULL, *gnorm = NULL, *cell = NULL;
    size_t t;
    svam_status st = svam_io_txn_add(txn, path, &w);
    if (st)
        return st;
    grad = (double *)malloc(3 * res->tets.nt * sizeof(double) + 1);
    gnorm = (double *)malloc(res->tets.nt * sizeof(double) + 1);
    cell = (double *)malloc(res->tets.nt * sizeof(double) + 1);
    if (!grad || !gnorm || !cell) {
        free(grad), free(gnorm), free(cell);
        snprintf(ctx->message, sizeof ctx->message, "out of memory (VTK fields)");
        return SVAM_E_NOMEM;
    }
    st = svam_fem_gradient(ctx, &res->tets, res->u, grad);
    for (t = 0; t < res->tets.nt && !st; t++) {
        gnorm[t] = sqrt(grad[3 * t] * grad[3 * t] + grad[3 * t + 1] * grad[3 * t + 1] +
                        grad[3 * t + 2] * grad[3 * t + 2]);
        cell[t] = res->tet_cell ? (double)res->tet_cell[t] : 0.0;
    }
    pf.name = "u", pf.values = res->u, pf.components = 1;
    cf[0].name = "grad_u_norm", cf[0].values = gnorm, cf[0].components = 1;
    cf[1].name = "cell", cf[1].values = cell, cf[1].components = 1;
    if (!st)
        st = svam_io_write_vtk_to(w, &res->tets, &pf, 1, cf, 2);
    free(grad), free(gnorm), free(cell);
    return st;
}

/* The picture a user looks at first: the section through the middle of the circuit
 * (z at the centre of the outline), materials in blue and orange, components grey. */
static svam_status write_section_picture(svam_ctx *ctx, svam_io_txn *txn, const char *outdir,
                                         const svam_result *res, const inputs *in)
{
    svam_render_layer *layers;
    svam_io_writer *w;
    char path[4096];
    double b[6];
    size_t n = 0, i;
    svam_status st;
    layers = (svam_render_layer *)calloc(in->n + 3, sizeof *layers);
    if (!layers) {
        snprintf(ctx->message, sizeof ctx->message, "out of memory (section picture)");
        return SVAM_E_NOMEM;
    }
    layers[n].mesh = &res->material[0], layers[n].rgb = SVAM_RENDER_RGB_MATERIAL_1;
    layers[n++].name = "material_1";
    layers[n].mesh = &res->material[1], layers[n].rgb = SVAM_RENDER_RGB_MATERIAL_2;
    layers[n++].name = "material_2";
    for (i = 0; i < in->n; i++)
        layers[n].mesh = &in->meshes[i], layers[n++].rgb = SVAM_RENDER_RGB_COMPONENT;
    if (in->has_outline) {
        layers[n].mesh = &in->outline, layers[n].rgb = SVAM_RENDER_RGB_OUTLINE;
        layers[n++].outline = 1;
        svam_mesh_bbox(&in->outline, b);
    } else
        memcpy(b, res->report.box, sizeof b);
    snprintf(path, sizeof path, "%s/section_z.png", outdir);
    st = svam_io_txn_add(txn, path, &w);
    if (!st)
        st = svam_render_section_png_to(ctx, w, layers, n, 2, 0.5 * (b[2] + b[5]), NULL);
    free(layers);
    return st;
}

static svam_status write_outputs(svam_ctx *ctx, const char *outdir, const svam_result *res,
                                 const char *json, int obj, const char *vtk, const inputs *in)
{
    svam_io_txn *txn;
    svam_io_writer *w;
    char path[4096];
    int k;
    svam_status st = svam_io_txn_begin(ctx, NULL, &txn);
    if (st)
        return st;
    for (k = 0; k < 2 && !st; k++) {
        snprintf(path, sizeof path, "%s/material_%d.stl", outdir, k + 1);
        st = svam_io_txn_add(txn, path, &w);
        if (!st)
            st = svam_io_write_mesh_to(w, &res->material[k], SVAM_FORMAT_STL_BINARY);
        if (!st && obj == 1) {
            snprintf(path, sizeof path, "%s/material_%d.obj", outdir, k + 1);
            st = svam_io_txn_add(txn, path, &w);
            if (!st)
                st = svam_io_write_mesh_to(w, &res->material[k], SVAM_FORMAT_OBJ);
        }
    }
    if (!st && obj == 2) { /* one object, a part per material, on extruders 1 and 2 */
        svam_3mf_part parts[2];
        memset(parts, 0, sizeof parts);
        parts[0].mesh = &res->material[0], parts[0].name = "material_1", parts[0].extruder = 1;
        parts[0].rgb = SVAM_RENDER_RGB_MATERIAL_1;
        parts[1].mesh = &res->material[1], parts[1].name = "material_2", parts[1].extruder = 2;
        parts[1].rgb = SVAM_RENDER_RGB_MATERIAL_2;
        snprintf(path, sizeof path, "%s/circuit.3mf", outdir);
        st = svam_io_txn_add(txn, path, &w);
        if (!st)
            st = svam_io_write_3mf_to(w, "svam", parts, 2);
    }
    if (!st) {
        snprintf(path, sizeof path, "%s/report.json", outdir);
        st = svam_io_txn_add(txn, path, &w);
        if (!st)
            st = svam_io_puts(w, json);
    }
    if (!st && vtk)
        st = write_vtk(ctx, txn, vtk, res);
    if (!st)
        st = write_section_picture(ctx, txn, outdir, res, in);
    if (st) {
        svam_io_txn_abort(txn);
        return st;
    }
    return svam_io_txn_commit(txn);
}

static void print_summary(const svam_report *r, const char *outdir)
{
    fprintf(stderr,
            "svam: %lu components, %lu sites, %lu tets, %lu unknowns (%d CG iterations)\n"
            "  material_1: %.6g mm^3 in %lu triangles, material_2: %.6g mm^3 in %lu "
            "triangles (fill %.3f)\n"
            "  eps_o %.4g, eps_e %.4g, stretch a = %.4g; layers %.3g (p1) .. %.3g (p95) "
            ".. %.3g mm, holds to f_c = %.4g GHz (p95)\n"
            "  %.2f s in all; written to %s/\n",
            (unsigned long)r->components, (unsigned long)r->sites, (unsigned long)r->tets,
            (unsigned long)r->unknowns, r->cg_iterations, r->volume[0],
            (unsigned long)r->output_triangles[0], r->volume[1],
            (unsigned long)r->output_triangles[1], r->fill_measured, r->eps_o, r->eps_e,
            r->stretch, r->t_min, r->t_p95, r->t_max, r->f_c * 1e-9, r->t_total, outdir);
}

static void print_stages(const svam_report *r)
{
    fprintf(stderr,
            "  stages (s): validate %.3f, cells %.3f, tetgen %.3f, fem %.3f, layers %.3f, "
            "clip %.3f, check %.3f\n",
            r->t_validate, r->t_cells, r->t_tetgen, r->t_fem, r->t_layers, r->t_clip,
            r->t_check);
}

int svam_cli_generate(int argc, char **argv)
{
    svam_ctx ctx;
    svam_options opt;
    cli_state cs;
    inputs in;
    svam_result res;
    char **files;
    size_t nfiles = 0;
    const char *outdir = NULL, *shape = NULL, *vtk = NULL;
    int i, obj = 0, rc, is_demo_cmd = !strcmp(argv[0], "demo"), layers_given = 0;
    int outdir_is_new;
    struct stat outdir_stat;
    char *json = NULL;
    svam_status st;

    svam_ctx_init(&ctx);
    svam_options_init(&opt);
    memset(&cs, 0, sizeof cs);
    files = (char **)calloc((size_t)argc + 1, sizeof *files);
    if (!files)
        return EXIT_USAGE;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        long n = 0;
        int ok = 1, takes = 1;
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            usage(stdout);
            free(files);
            return EXIT_OK;
        } else if (!strcmp(a, "-o") || !strcmp(a, "--output"))
            ok = (outdir = v) != NULL;
        else if (!strcmp(a, "--shape"))
            ok = (shape = v) != NULL;
        else if (!strcmp(a, "--vtk"))
            ok = (vtk = v) != NULL;
        else if (!strcmp(a, "--layers")) {
            ok = parse_int(a, v, 1, 1000, &n);
            opt.layers = (int)n;
            layers_given = 1;
        } else if (!strcmp(a, "--fill"))
            ok = parse_double(a, v, &opt.fill);
        else if (!strcmp(a, "--eps1"))
            ok = parse_double(a, v, &opt.eps1);
        else if (!strcmp(a, "--eps2"))
            ok = parse_double(a, v, &opt.eps2);
        else if (!strcmp(a, "--box-scale"))
            ok = parse_double(a, v, &opt.box_scale);
        else if (!strcmp(a, "--spacing"))
            ok = parse_double(a, v, &opt.spacing);
        else if (!strcmp(a, "--mesh-size"))
            ok = parse_double(a, v, &opt.mesh_size);
        else if (!strcmp(a, "--quality"))
            ok = parse_double(a, v, &opt.quality);
        else if (!strcmp(a, "--tolerance"))
            ok = parse_double(a, v, &opt.tolerance);
        else if (!strcmp(a, "--tol"))
            ok = parse_double(a, v, &opt.solver_tol);
        else if (!strcmp(a, "--min-wall"))
            ok = parse_double(a, v, &opt.min_wall);
        else if (!strcmp(a, "--frequency"))
            ok = parse_double(a, v, &opt.design_frequency);
        else if (!strcmp(a, "--max-tets")) {
            ok = parse_int(a, v, 1000, 2000000000L, &n);
            opt.max_tets = (size_t)n;
        } else if (!strcmp(a, "--max-seconds")) {
            ok = parse_double(a, v, &opt.max_seconds);
            if (ok && opt.max_seconds < 0) {
                fprintf(stderr, "svam generate: --max-seconds wants seconds >= 0, not '%s'\n", v);
                ok = 0;
            }
        } else if (!strcmp(a, "--max-memory")) {
            ok = parse_int(a, v, 0, 1L << 30, &n);
            opt.max_memory_mb = (size_t)n;
        } else if (!strcmp(a, "--repair")) {
            ok = v && svam_cli_parse_repair("svam generate", v, &opt.repair,
                                            &opt.repair_weld_tolerance,
                                            &opt.repair_max_hole_edges);
        } else if (!strcmp(a, "--levels")) {
            ok = v && (!strcmp(v, "equal") || !strcmp(v, "field"));
            opt.level_rule = ok && !strcmp(v, "field") ? SVAM_LEVELS_FIELD : SVAM_LEVELS_EQUAL;
            if (!ok)
                fprintf(stderr, "svam generate: --levels wants equal or field\n");
        } else if (!strcmp(a, "--format")) {
            ok = v && (!strcmp(v, "stl") || !strcmp(v, "obj") || !strcmp(v, "3mf"));
            obj = !ok ? 0 : !strcmp(v, "obj") ? 1 : !strcmp(v, "3mf") ? 2 : 0;
            if (!ok)
                fprintf(stderr, "svam generate: --format wants stl, obj or 3mf\n");
        } else {
            takes = 0;
            if (!strcmp(a, "--no-check"))
                opt.check_outputs = 0;
            else if (!strcmp(a, "--float")) /* the default; kept for old scripts */
                opt.float_output = 1;
            else if (!strcmp(a, "--doubles"))
                opt.float_output = 0;
            else if (!strcmp(a, "-q") || !strcmp(a, "--quiet"))
                cs.quiet = 1;
            else if (!strcmp(a, "-v") || !strcmp(a, "--verbose"))
                cs.verbose = 1;
            else if (a[0] == '-' && a[1]) {
                fprintf(stderr, "svam generate: unknown option '%s' (see svam generate --help)\n", a);
                ok = 0;
            } else
                files[nfiles++] = argv[i];
        }
        if (!ok) {
            if (takes && !v)
                fprintf(stderr, "svam generate: %s needs a value\n", a);
            free(files);
            return EXIT_USAGE;
        }
        i += takes;
    }
    if (opt.design_frequency > 0 && !layers_given)
        opt.layers = 0; /* N from the frequency */
    if (!outdir && is_demo_cmd)
        outdir = "svam-demo";
    if (!outdir) {
        fprintf(stderr, "svam generate: no output directory: add -o OUTDIR\n");
        free(files);
        return EXIT_USAGE;
    }
    if (shape && nfiles == 0) {
        fprintf(stderr, "svam generate: --shape given but no component files\n");
        free(files);
        return EXIT_USAGE;
    }
    cs.tty = isatty(2);
    ctx.progress = progress_cb;
    ctx.progress_user = &cs;
    ctx.log = log_cb;
    ctx.log_user = &cs;
    signal(SIGINT, on_sigint);

    if (!load_inputs(&ctx, files, nfiles, shape, &in) || !weld_inputs(&ctx, &in)) {
        inputs_free(&ctx, &in);
        free(files);
        return EXIT_USAGE;
    }
    free(files);
    /* The directory is made before the run, so that one that cannot be made fails at
       once, not after minutes; a refused run removes it again if it made it (rmdir only
       removes it empty), so nothing is left behind. */
    outdir_is_new = stat(outdir, &outdir_stat) != 0;
    if (!make_dir(outdir)) {
        inputs_free(&ctx, &in);
        return EXIT_WRITE_FAILED;
    }
    st = svam_generate(&ctx, in.list, in.n, in.has_outline ? &in.outline : NULL, &opt, &res);
    if (cs.tty && !cs.quiet)
        fprintf(stderr, "\r%60s\r", "");
    if (st) {
        fprintf(stderr, "svam generate: %s\n", ctx.message);
        inputs_free(&ctx, &in);
        if (outdir_is_new)
            rmdir(outdir);
        return exit_code_for(st);
    }
    st = svam_report_json(&ctx, &res.report, &opt, in.list, in.n, &json);
    if (!st)
        st = write_outputs(&ctx, outdir, &res, json, obj, vtk, &in);
    rc = EXIT_OK;
    if (!st && in.demo && !write_demo_inputs(&ctx, outdir, &in))
        rc = EXIT_WRITE_FAILED;
    if (st) {
        fprintf(stderr, "svam generate: %s\n", ctx.message);
        rc = st == SVAM_E_NOMEM ? EXIT_GENERATE_FAILED : EXIT_WRITE_FAILED;
    } else if (!cs.quiet) {
        int w;
        print_summary(&res.report, outdir);
        if (cs.verbose)
            print_stages(&res.report);
        for (w = 0; w < res.report.nwarnings; w++)
            fprintf(stderr, "warning: %s\n", res.report.warnings[w]);
    }
    svam_free(&ctx, json);
    svam_result_free(&ctx, &res);
    inputs_free(&ctx, &in);
    return rc;
}
