/* bench/pipeline_bench.c — svam_generate end to end: the demo circuit and grids of 5, 20
 * and 100 box/cylinder components (varied rotations) inside a box outline, and two
 * 5×5×2 mm boxes face to face at a gap G mm (scenes gapG; the series gap0.3, gap0.1,
 * gap0.05, gap0.01 shows how the cost follows the narrowest gap).
 * Based on: the pipeline of include/svam/svam.h; per-stage times from its report.
 * Usage: pipeline_bench [--scenes demo,5,20,100,gap0.3,...] [--layers N] [--spacing H]
 *        [--mesh-size H] [--tolerance MM] (default: the library's, 0.1 mm)
 * Each scene runs in a child process of its own, so its peak RSS (getrusage) is that
 * scene's alone; "rss_tetgen_mb" is the peak of the TetGen child (RUSAGE_CHILDREN).
 * One JSON line per scene: size = tets, seconds = t_total, throughput = tets per second,
 * t_* the report's stage times, the meshings and the tets within / beyond the outline's
 * reach, cpu_seconds this scene's CPU (self + TetGen). */
#define _XOPEN_SOURCE 700
#include "svam/svam.h"
#include "bench_report.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

typedef struct bench_opts {
    int layers;
    double spacing, mesh_size;
    double tolerance; /* < 0: the library's default */
} bench_opts;

typedef struct scene {
    svam_mesh *parts;
    size_t n;
    svam_mesh outline;
} scene;

static void scene_free(svam_ctx *ctx, scene *s)
{
    size_t i;
    for (i = 0; i < s->n; i++)
        svam_mesh_free(ctx, &s->parts[i]);
    free(s->parts);
    svam_mesh_free(ctx, &s->outline);
    memset(s, 0, sizeof *s);
}

static svam_status demo_scene(svam_ctx *ctx, scene *s)
{
    svam_mesh *parts;
    const char *const *names;
    size_t i;
    svam_status st = svam_demo_circuit(ctx, &parts, &names, &s->n, &s->outline);
    if (st)
        return st;
    s->parts = (svam_mesh *)calloc(s->n, sizeof *s->parts);
    for (i = 0; i < s->n; i++) {
        if (s->parts)
            s->parts[i] = parts[i];
        else
            svam_mesh_free(ctx, &parts[i]);
    }
    svam_free(ctx, parts);
    return s->parts ? SVAM_OK : SVAM_E_NOMEM;
}

/* n components on a square-ish grid with a 7 mm pitch; even ones boxes, odd ones
 * cylinders, rotated by angles that differ from one component to the next. */
static svam_status grid_scene(svam_ctx *ctx, size_t n, scene *s)
{
    const double pitch = 7.0, height = 12.0;
    size_t cols = 1, rows, i;
    svam_status st = SVAM_OK;
    double size[3];
    while (cols * cols < n)
        cols++;
    rows = (n + cols - 1) / cols;
    s->parts = (svam_mesh *)calloc(n, sizeof *s->parts);
    if (!s->parts)
        return SVAM_E_NOMEM;
    s->n = n;
    for (i = 0; i < n && st == SVAM_OK; i++) {
        svam_placement p;
        p.rotate_deg[0] = (double)((i * 37) % 90);
        p.rotate_deg[1] = (double)((i * 23) % 60);
        p.rotate_deg[2] = (double)((i * 11) % 45) + 7.5;
        p.translate[0] = pitch * ((double)(i % cols) - 0.5 * (double)(cols - 1));
        p.translate[1] = pitch * ((double)(i / cols) - 0.5 * (double)(rows - 1));
        p.translate[2] = 0.0;
        if (i % 2 == 0) {
            size[0] = 3.0 + 0.1 * (double)(i % 5), size[1] = 2.0, size[2] = 1.5;
            st = svam_shape_box(ctx, size, &p, &s->parts[i]);
        } else {
            st = svam_shape_cylinder(ctx, 1.0, 3.0, 16, &p, &s->parts[i]);
        }
    }
    if (st == SVAM_OK) {
        size[0] = pitch * (double)cols + 4.0;
        size[1] = pitch * (double)rows + 4.0;
        size[2] = height;
        st = svam_shape_box(ctx, size, NULL, &s->outline);
    }
    return st;
}

/* Two 5×5×2 mm boxes side by side along x, gap mm apart, no outline (the box is the
 * outline). */
static svam_status gap_scene(svam_ctx *ctx, double gap, scene *s)
{
    double size[3] = {5.0, 5.0, 2.0};
    svam_placement p;
    svam_status st = SVAM_OK;
    int k;
    s->parts = (svam_mesh *)calloc(2, sizeof *s->parts);
    if (!s->parts)
        return SVAM_E_NOMEM;
    s->n = 2;
    memset(&p, 0, sizeof p);
    for (k = 0; k < 2 && st == SVAM_OK; k++) {
        p.translate[0] = k ? 2.5 + 0.5 * gap : -2.5 - 0.5 * gap;
        st = svam_shape_box(ctx, size, &p, &s->parts[k]);
    }
    return st;
}

static void print_report(const char *name, const svam_report *r)
{
    double tets = (double)r->tets;
    bench_json_begin(name, tets, r->t_total, r->t_total > 0 ? tets / r->t_total : 0.0);
    bench_json_num("components", (double)r->components);
    bench_json_stage_seconds(r);
    bench_json_mesh_figures(r);
    bench_json_num("t_total", r->t_total);
    bench_json_num("cpu_seconds", bench_cpu_seconds());
    bench_json_num("sites", (double)r->sites);
    bench_json_num("tets", tets);
    bench_json_num("unknowns", (double)r->unknowns);
    bench_json_num("cg_iterations", (double)r->cg_iterations);
    bench_json_num("triangles_1", (double)r->output_triangles[0]);
    bench_json_num("triangles_2", (double)r->output_triangles[1]);
    /* binary STL: 84-byte header and count, 50 bytes a triangle */
    bench_json_num("stl_bytes", 168.0 + 50.0 * (double)(r->output_triangles[0] + r->output_triangles[1]));
    /* flat across scenes when the cost grows like n log n in the number of tets */
    bench_json_num("us_per_tet_log2tet", tets > 1 ? 1e6 * r->t_total / (tets * log2(tets)) : 0.0);
    bench_json_num("volume_error", r->volume_error);
    bench_json_num("rss_self_mb", bench_rss_mb(RUSAGE_SELF));
    bench_json_num("rss_tetgen_mb", bench_rss_mb(RUSAGE_CHILDREN));
    bench_json_end();
}

/* The library's notes and warnings (repairs, float rounding) go to stderr, which bench/run
 * keeps in bench-logs/. */
static void log_to_stderr(void *user, int level, const char *text)
{
    fprintf(stderr, "%s: %s%s\n", (const char *)user, level ? "warning: " : "", text);
}

/* Build one scene ("demo" or a component count), generate, print its line. 0 = ok. */
static int run_scene(const char *which, const bench_opts *bo)
{
    svam_ctx ctx;
    scene s;
    svam_input *in;
    svam_options opt;
    svam_result res;
    char name[64];
    size_t i;
    int rc = 1;
    svam_status st;

    memset(&s, 0, sizeof s);
    svam_ctx_init(&ctx);
    if (strcmp(which, "demo") == 0) {
        st = demo_scene(&ctx, &s);
        snprintf(name, sizeof name, "pipeline_demo");
    } else if (strncmp(which, "gap", 3) == 0) {
        double g = strtod(which + 3, NULL);
        if (!(g > 0 && g < 5)) {
            fprintf(stderr, "pipeline_bench: bad scene '%s' (gapG, 0 < G < 5 mm)\n", which);
            return 1;
        }
        st = gap_scene(&ctx, g, &s);
        snprintf(name, sizeof name, "pipeline_gap_%g", g);
    } else {
        long n = strtol(which, NULL, 10);
        if (n < 1 || n > 10000) {
            fprintf(stderr, "pipeline_bench: bad scene '%s' (demo or a component count)\n", which);
            return 1;
        }
        st = grid_scene(&ctx, (size_t)n, &s);
        snprintf(name, sizeof name, "pipeline_grid_%ld", n);
    }
    in = st == SVAM_OK ? (svam_input *)calloc(s.n, sizeof *in) : NULL;
    if (!in) {
        fprintf(stderr, "pipeline_bench: scene %s: %s\n", which, st ? ctx.message : "out of memory");
        scene_free(&ctx, &s);
        return 1;
    }
    for (i = 0; i < s.n; i++)
        in[i].mesh = &s.parts[i], in[i].name = NULL;
    ctx.log = log_to_stderr;
    ctx.log_user = name;
    svam_options_init(&opt);
    opt.layers = bo->layers;
    opt.spacing = bo->spacing;
    opt.mesh_size = bo->mesh_size;
    if (bo->tolerance >= 0)
        opt.tolerance = bo->tolerance;
    if (svam_generate(&ctx, in, s.n, s.outline.nt ? &s.outline : NULL, &opt, &res) == SVAM_OK) {
        print_report(name, &res.report);
        svam_result_free(&ctx, &res);
        rc = 0;
    } else {
        fprintf(stderr, "pipeline_bench: %s: %s\n", name, ctx.message);
    }
    free(in);
    scene_free(&ctx, &s);
    return rc;
}

/* A child per scene: its peak RSS is the scene's own. */
static int run_isolated(const char *which, const bench_opts *bo)
{
    int status;
    pid_t pid;
    fflush(stdout);
    pid = fork();
    if (pid < 0)
        return run_scene(which, bo);
    if (pid == 0)
        _exit(run_scene(which, bo));
    if (waitpid(pid, &status, 0) != pid)
        return 1;
    return !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}

static int usage(void)
{
    fprintf(stderr, "usage: pipeline_bench [--scenes demo,5,20,100,gap0.3,gap0.1,gap0.05,gap0.01] "
                    "[--layers N] [--spacing H] [--mesh-size H] [--tolerance MM]\n");
    return 2;
}

int main(int argc, char **argv)
{
    char scenes[256] = "demo,5,20,100";
    bench_opts bo = {8, 0.0, 0.0, -1.0};
    char *tok;
    int i, failed = 0;

    for (i = 1; i < argc; i++) {
        if (i + 1 >= argc)
            return usage();
        if (strcmp(argv[i], "--scenes") == 0)
            snprintf(scenes, sizeof scenes, "%s", argv[++i]);
        else if (strcmp(argv[i], "--layers") == 0)
            bo.layers = atoi(argv[++i]);
        else if (strcmp(argv[i], "--spacing") == 0)
            bo.spacing = atof(argv[++i]);
        else if (strcmp(argv[i], "--mesh-size") == 0)
            bo.mesh_size = atof(argv[++i]);
        else if (strcmp(argv[i], "--tolerance") == 0)
            bo.tolerance = atof(argv[++i]);
        else
            return usage();
    }
    for (tok = strtok(scenes, ","); tok; tok = strtok(NULL, ","))
        failed |= run_isolated(tok, &bo);
    return failed;
}
