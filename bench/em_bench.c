/* bench/em_bench.c — the default coupler of `svam coupler` (six claddings) at the default
 * grid and at half its steps: coupling lengths, CPU seconds, their change when the grid is
 * halved and the distance to the exact supermode result; the whole default run's time.
 * Usage: em_bench [--no-halved]. One JSON line per case and grid, then a summary.
 * Based on: svam/em.h. */
#define _XOPEN_SOURCE 700
#include "bench_util.h"
#include "svam/em.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define N_CASES 6

int main(int argc, char **argv)
{
    const char *names[N_CASES] = {"air", "eps2", "eps_e", "eps_o", "NUM", "layers"};
    double ex[N_CASES] = {1, 2.5, 4, 6.25, 4, 4}, ey[N_CASES] = {1, 2.5, 4, 6.25, 6.25, 6.25};
    double len[2][N_CASES], total[2] = {0, 0}, worst_change = 0, worst_exact = 0;
    int halved = !(argc > 1 && !strcmp(argv[1], "--no-halved")), k, pass;
    svam_ctx ctx;
    svam_ctx_init(&ctx);
    for (pass = 0; pass < 1 + halved; pass++) {
        for (k = 0; k < N_CASES; k++) {
            svam_em_coupler c;
            svam_em_coupler_options o;
            svam_em_coupler_result r;
            double exact = 0, t0, t1;
            svam_em_coupler_init(&c, ex[k]);
            c.eps_y = ey[k];
            if (k == 5)
                c.cladding = SVAM_EM_LAYERS;
            svam_em_coupler_options_init(&o);
            o.dx /= 1 + pass;
            o.dy /= 1 + pass;
            t0 = bench_process_cpu_seconds();
            if (svam_em_coupler_exact(&ctx, &c, &exact, NULL, NULL) != SVAM_OK ||
                svam_em_coupler_run(&ctx, &c, &o, &r) != SVAM_OK) {
                fprintf(stderr, "em_bench: %s: %s\n", names[k], ctx.message);
                return 1;
            }
            t1 = bench_process_cpu_seconds() - t0;
            total[pass] += t1;
            len[pass][k] = r.coupling_length;
            bench_json_begin("em_coupler", (double)(r.nx * r.ny), t1, (double)(r.nx * r.ny) / t1);
            bench_json_str("case", names[k]);
            bench_json_num("dx", o.dx);
            bench_json_num("dy", o.dy);
            bench_json_num("nx", (double)r.nx);
            bench_json_num("ny", (double)r.ny);
            bench_json_num("coupling_length", r.coupling_length);
            bench_json_num("exact", exact);
            bench_json_num("error_pct", 100 * (r.coupling_length / exact - 1));
            bench_json_num("max_transfer", r.max_transfer);
            bench_json_num("complements", (double)r.stats.complements);
            bench_json_num("gmres_iterations", (double)r.stats.iterations);
            if (pass == 1) {
                double ch = 100 * (r.coupling_length / len[0][k] - 1);
                bench_json_num("change_when_halved_pct", ch);
                if (fabs(ch) > worst_change)
                    worst_change = fabs(ch);
            }
            if (fabs(r.coupling_length / exact - 1) > worst_exact && pass == 0)
                worst_exact = fabs(r.coupling_length / exact - 1);
            bench_json_end();
            fflush(stdout);
            svam_em_coupler_result_free(&ctx, &r);
        }
    }
    bench_json_begin("em_coupler_default_run", N_CASES, total[0], N_CASES / total[0]);
    bench_json_num("worst_error_vs_exact_pct", 100 * worst_exact);
    if (halved) {
        bench_json_num("halved_run_seconds", total[1]);
        bench_json_num("worst_change_when_halved_pct", worst_change);
    }
    bench_json_end();
    return 0;
}
