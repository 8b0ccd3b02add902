/* bench/fem_bench.c — P1 assembly and Laplace solve timings on Kuhn-split grids (a
 * jittered ~1M-tet grid with an SVAM-like problem: u = 0 on a ball of nodes, u = 1 on the
 * outer boundary, ~132k unknowns; and a plain grid with ~1M unknowns). JSON lines.
 * Usage: fem_bench [all|assemble|svam|grid] [threads]
 * Based on: nothing beyond the fem module itself. */
#define _XOPEN_SOURCE 700
#include "svam/fem.h"
#include "fem_meshes.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/resource.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU seconds of the whole process (all threads): meaningful when the machine is shared. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double peak_rss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

static const char *pname(svam_precond p)
{
    return p == SVAM_PRECOND_JACOBI ? "jacobi" : p == SVAM_PRECOND_IC0 ? "ic0" : "amg";
}

static void bench_assemble(int n)
{
    svam_ctx ctx;
    svam_tetmesh m;
    svam_csr K;
    double t0, t, c0, c;
    int rep;
    svam_ctx_init(&ctx);
    if (fem_grid_mesh(n, n, n, 1.0 / n, 0.15, 7u, &m))
        return;
    for (rep = 0; rep < 3; rep++) {
        t0 = now();
        c0 = cpu_now();
        if (svam_fem_assemble_laplace(&ctx, &m, &K) != SVAM_OK) {
            fprintf(stderr, "assemble: %s\n", ctx.message);
            break;
        }
        t = now() - t0;
        c = cpu_now() - c0;
        printf("{\"bench\":\"fem_assemble\",\"size\":%lu,\"seconds\":%.4f,\"throughput\":%.0f,"
               "\"nnz\":%lu,\"cpu_s\":%.4f,\"peak_rss_mb\":%.1f}\n", (unsigned long)m.nt, t,
               (double)m.nt / t, (unsigned long)K.nnz, c, peak_rss_mb());
        svam_csr_free(&ctx, &K);
    }
    fem_mesh_free(&m);
}

/* u = 0 within radius rin of the centre, u = 1 on the outer faces. */
static void svam_bc(const svam_tetmesh *m, double side, double rin, uint8_t *fix, double *u)
{
    size_t v;
    for (v = 0; v < m->nv; v++) {
        const double *x = m->V + 3 * v;
        double dx = x[0] - 0.5 * side, dy = x[1] - 0.5 * side, dz = x[2] - 0.5 * side;
        int outer = x[0] <= 0.0 || x[1] <= 0.0 || x[2] <= 0.0 || x[0] >= side ||
                    x[1] >= side || x[2] >= side;
        fix[v] = 0;
        u[v] = 0.0;
        if (outer) {
            fix[v] = 1;
            u[v] = 1.0;
        } else if (dx * dx + dy * dy + dz * dz <= rin * rin) {
            fix[v] = 1;
        }
    }
}

static void bench_solve(const char *name, svam_tetmesh *m, double side, double rin,
                        svam_precond pc, int threads)
{
    svam_ctx ctx;
    svam_solver_options o;
    svam_solver_report r;
    uint8_t *fix = (uint8_t *)malloc(m->nv);
    double *u = (double *)malloc(m->nv * sizeof(double));
    double t0, t, c0, c;
    svam_status st;
    svam_ctx_init(&ctx);
    svam_solver_options_init(&o);
    svam_solver_report_init(&r);
    o.precond = pc;
    o.threads = threads;
    if (!fix || !u)
        goto done;
    svam_bc(m, side, rin, fix, u);
    t0 = now();
    c0 = cpu_now();
    st = svam_fem_solve_laplace(&ctx, m, fix, u, &o, &r);
    t = now() - t0;
    c = cpu_now() - c0;
    if (st != SVAM_OK)
        fprintf(stderr, "%s: %s\n", name, ctx.message);
    printf("{\"bench\":\"%s_%s\",\"size\":%lu,\"seconds\":%.4f,\"throughput\":%.0f,"
           "\"tets\":%lu,\"nnz\":%lu,\"iterations\":%d,\"rel_residual\":%.3g,"
           "\"assemble_s\":%.4f,\"setup_s\":%.4f,\"solve_s\":%.4f,\"setup_plus_solve_s\":%.4f,"
           "\"precond_used\":\"%s\",\"levels\":%d,\"op_complexity\":%.3f,\"threads\":%d,"
           "\"cpu_s\":%.4f,\"status\":\"%s\",\"peak_rss_mb\":%.1f}\n",
           name, pname(pc), (unsigned long)r.unknowns, t, (double)r.unknowns / t,
           (unsigned long)m->nt, (unsigned long)r.nnz, r.iterations, r.rel_residual,
           r.assemble_seconds, r.setup_seconds, r.solve_seconds,
           r.setup_seconds + r.solve_seconds, pname(r.precond_used), r.amg_levels,
           r.amg_operator_complexity, threads, c, svam_status_name(st), peak_rss_mb());
    fflush(stdout);
done:
    free(fix);
    free(u);
}

int main(int argc, char **argv)
{
    const char *what = argc > 1 ? argv[1] : "all";
    int threads = argc > 2 ? atoi(argv[2]) : 2;
    int all = strcmp(what, "all") == 0;
    svam_tetmesh m;
    if (all || strcmp(what, "assemble") == 0)
        bench_assemble(55);
    if (all || strcmp(what, "svam") == 0 || strcmp(what, "svam_amg") == 0) {
        int full = strcmp(what, "svam_amg") != 0;
        if (fem_grid_mesh(52, 52, 52, 1.0 / 52, 0.15, 11u, &m) == 0) {
            bench_solve("fem_svam132k", &m, 1.0, 0.15, SVAM_PRECOND_AMG, threads);
            if (full) {
                bench_solve("fem_svam132k", &m, 1.0, 0.15, SVAM_PRECOND_JACOBI, threads);
                bench_solve("fem_svam132k", &m, 1.0, 0.15, SVAM_PRECOND_IC0, threads);
            }
            if (fem_mesh_shuffle(&m, 5u) == 0)
                bench_solve("fem_svam132k_shuffled", &m, 1.0, 0.15, SVAM_PRECOND_AMG, threads);
            fem_mesh_free(&m);
        }
    }
    if (all || strcmp(what, "grid") == 0) {
        if (fem_grid_mesh(101, 101, 101, 1.0 / 101, 0.0, 1u, &m) == 0) {
            bench_solve("fem_grid1M", &m, 1.0, 0.15, SVAM_PRECOND_AMG, threads);
            fem_mesh_free(&m);
        }
    }
    return 0;
}
