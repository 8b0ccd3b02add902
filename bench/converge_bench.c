/* bench/converge_bench.c — how the layers converge with the interface tolerance on the
 * demo circuit: for each tolerance, seconds per stage, meshing passes, tets within and
 * beyond the outline's reach, the estimate reached, and how the z = 0 section differs
 * from the run at the next smaller tolerance (area where the materials disagree, and the
 * largest and 99th-percentile shift of the material-1 boundary), measured on the output
 * meshes only (tests/svam/section_compare.c).
 * converge_bench [TOL ...]   (default: 0.4 0.2 0.1 0.05)
 * Based on: nothing beyond the pipeline it measures. */
#define _XOPEN_SOURCE 700
#include "bench_report.h"
#include "section_compare.h"
#include "svam/svam.h"

#include <stdlib.h>
#include <string.h>

#define MAX_RUNS 8

typedef struct run {
    double tol;
    svam_result res;
    double seconds;
    int ok;
} run;

int main(int argc, char **argv)
{
    double tols[MAX_RUNS] = {0.4, 0.2, 0.1, 0.05};
    int nt = 4, i;
    svam_ctx ctx;
    svam_mesh *parts = NULL, outline;
    const char *const *names;
    svam_input in[16];
    size_t n, c;
    run runs[MAX_RUNS];
    if (argc > 1) {
        nt = argc - 1 < MAX_RUNS ? argc - 1 : MAX_RUNS;
        for (i = 0; i < nt; i++)
            tols[i] = atof(argv[i + 1]);
    }
    svam_ctx_init(&ctx);
    if (svam_demo_circuit(&ctx, &parts, &names, &n, &outline) || n > 16) {
        fprintf(stderr, "converge_bench: demo circuit: %s\n", ctx.message);
        return 1;
    }
    for (c = 0; c < n; c++)
        in[c].mesh = &parts[c], in[c].name = names[c];
    memset(runs, 0, sizeof runs);
    for (i = 0; i < nt; i++) {
        svam_options o;
        double t0 = bench_now();
        svam_options_init(&o);
        o.tolerance = tols[i];
        runs[i].tol = tols[i];
        runs[i].ok = svam_generate(&ctx, in, n, &outline, &o, &runs[i].res) == SVAM_OK;
        runs[i].seconds = bench_now() - t0;
        if (!runs[i].ok)
            fprintf(stderr, "converge_bench: tolerance %g: %s\n", tols[i], ctx.message);
    }
    for (i = 0; i < nt; i++) {
        const svam_report *r = &runs[i].res.report;
        section_difference d;
        char name[64];
        memset(&d, 0, sizeof d);
        if (!runs[i].ok)
            continue;
        if (i + 1 < nt && runs[i + 1].ok)
            section_compare(runs[i].res.material, runs[i + 1].res.material, 2, 0.0, 2000, &d);
        snprintf(name, sizeof name, "converge_demo_tol_%g", tols[i]);
        bench_json_begin(name, (double)r->tets, runs[i].seconds, r->tets / runs[i].seconds);
        bench_json_num("tolerance_mm", tols[i]);
        bench_json_mesh_figures(r);
        bench_json_stage_seconds(r);
        if (i + 1 < nt && runs[i + 1].ok) {
            bench_json_num("vs_next_tolerance", tols[i + 1]);
            bench_json_num("section_disagreement", d.disagreement);
            bench_json_num("section_max_shift_mm", d.max_shift);
            bench_json_num("section_p99_shift_mm", d.p99_shift);
        }
        bench_json_end();
    }
    for (i = 0; i < nt; i++)
        svam_result_free(&ctx, &runs[i].res);
    for (c = 0; c < n; c++)
        svam_mesh_free(&ctx, &parts[c]);
    svam_free(&ctx, parts);
    svam_mesh_free(&ctx, &outline);
    return 0;
}
