/* bench/csg_bench.c — exact Booleans: (a) a 100k-triangle sphere ∩ a box, (b) two
 * 200k-triangle spheres, each operation, (c) ten nested sphere shells of 20k triangles
 * each ∩ a box cutting through all of them (the SVAM case). One JSON line per figure;
 * "size" is the input triangle count, "out_triangles" the result's. If node and the npm
 * package manifold-3d are available (MANIFOLD_DIR, default /tmp/m3d), the same inputs are
 * written to /tmp and bench/csg_manifold_peer.mjs times Manifold on them (best of 3 after a
 * warm-up; CSG_BENCH_NO_PEER=1 skips it). svam is timed the same way ("seconds"), and its
 * first, cold run is reported too ("cold_seconds": fresh pages from the system, which cost
 * much in a VM). CSG_BENCH_STAGES=1 prints stage times of the cold run and log lines (a
 * retry notice among them) to stderr; CSG_BENCH_REPS=n sets the warm runs (3; 0: only the
 * cold one). "retries" counts the Boolean's thorough reruns, "minor_faults" the page
 * faults of one warm run. After all cases, a line per case "csg_..._pool": the best of the warm
 * runs through an svam_pool (the allocator for repeated calls: the scratch pages stay
 * with the process between calls, as the peer's WebAssembly heap keeps them), after one
 * run that fills the pool.
 *   csg_bench [a|b|c|all] [--no-check-inputs] */
#define _XOPEN_SOURCE 700
#include "shapes.h"
#include "svam/csg.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static long minor_faults(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_minflt;
}

static double peak_rss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

static double stage_t0;
static int stage_cb(void *user, const char *stage, double f)
{
    (void)user;
    fprintf(stderr, "  %s %.3f at %.3f s (cpu %.3f)\n", stage, f, now() - stage_t0, (double)clock() / CLOCKS_PER_SEC);
    return 0;
}

/* Retries of the Boolean (its thorough rerun) are counted into "retries"; with
 * CSG_BENCH_STAGES every log line goes to stderr too. */
static int retries;
static void log_cb(void *user, int level, const char *text)
{
    (void)user;
    if (strstr(text, "retrying"))
        retries++;
    if (getenv("CSG_BENCH_STAGES"))
        fprintf(stderr, "  log %d: %s\n", level, text);
}

/* The optional Manifold peer: write both inputs and run the node script when available. */
static int write_bin(const char *path, const svam_mesh *m)
{
    FILE *f = fopen(path, "wb");
    uint64_t h[2];
    int ok;
    if (!f)
        return 0;
    h[0] = m->nv;
    h[1] = m->nt;
    ok = fwrite(h, sizeof h, 1, f) == 1 && fwrite(m->V, sizeof(double), 3 * m->nv, f) == 3 * m->nv &&
         fwrite(m->T, sizeof(uint32_t), 3 * m->nt, f) == 3 * m->nt;
    return fclose(f) == 0 && ok;
}

static void run_peer(const char *name, const svam_mesh *a, const svam_mesh *b, const char *op)
{
    const char *dir = getenv("MANIFOLD_DIR") ? getenv("MANIFOLD_DIR") : "/tmp/m3d";
    char cmd[2048], probe[1024];
    FILE *f;
    snprintf(probe, sizeof probe, "%s/node_modules/manifold-3d/manifold.js", dir);
    f = fopen(probe, "r");
    if (!f)
        return;
    fclose(f);
    if (!write_bin("/tmp/csg_bench_a.bin", a) || !write_bin("/tmp/csg_bench_b.bin", b))
        return;
    snprintf(cmd, sizeof cmd, "MANIFOLD_DIR='%s' node '%s' /tmp/csg_bench_a.bin /tmp/csg_bench_b.bin %s %s",
             dir, CSG_PEER_SCRIPT, op, name);
    fflush(stdout);
    if (system(cmd) != 0)
        fprintf(stderr, "csg_bench: the manifold-3d peer failed\n");
    remove("/tmp/csg_bench_a.bin");
    remove("/tmp/csg_bench_b.bin");
}

static const char *op_name(svam_csg_op op)
{
    return op == SVAM_CSG_UNION ? "union" : op == SVAM_CSG_INTERSECTION ? "intersection" : "difference";
}

/* One Boolean into *r; *sec / *cpu its wall and CPU seconds. */
static svam_status run_one(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, svam_csg_op op,
                           int check, double *sec, double *cpu, svam_csg_result *r)
{
    svam_csg_options opt;
    double t0, c0;
    svam_status st;
    svam_csg_options_init(&opt);
    opt.check_inputs = check;
    t0 = now();
    c0 = (double)clock() / CLOCKS_PER_SEC;
    stage_t0 = t0;
    st = svam_csg_boolean(ctx, a, b, op, &opt, r);
    *sec = now() - t0;
    *cpu = (double)clock() / CLOCKS_PER_SEC - c0;
    return st;
}

/* The best of reps warm runs through an svam_pool (into *best), after one that fills it. */
static svam_status run_pooled(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b,
                              svam_csg_op op, int check, int reps, double *best)
{
    svam_pool *pool;
    svam_ctx pctx = *ctx;
    svam_csg_result r;
    double t, cpu;
    svam_status st = svam_pool_create(NULL, 0, &pool);
    int i;
    *best = 0.0;
    if (st)
        return st;
    pctx.allocator = svam_pool_allocator(pool);
    for (i = 0; i <= reps && !st; i++) {
        st = run_one(&pctx, a, b, op, check, &t, &cpu, &r);
        if (!st)
            svam_csg_result_free(&pctx, &r);
        if (i == 1 || (i > 1 && t < *best))
            *best = t;
    }
    if (st)
        memcpy(ctx->message, pctx.message, sizeof ctx->message);
    svam_pool_destroy(pool);
    return st;
}

/* The first run is timed cold ("cold_seconds": fresh pages from the system, as a one-shot
 * caller sees it); then, like the peer, the best of 3 after it ("seconds"). */
/* 0: the plain runs (and the peer) of every case; 1: then the pooled runs of every case, so
 * that the pool's kept blocks do not add to the plain runs' peak RSS. */
static int pool_pass;

static int run(svam_ctx *ctx, const char *name, const svam_mesh *a, const svam_mesh *b,
               svam_csg_op op, int check)
{
    svam_csg_result r;
    double t, cpu, cold, coldcpu, best, bestcpu;
    long faults = 0;
    svam_status st;
    int i, reps = getenv("CSG_BENCH_REPS") ? atoi(getenv("CSG_BENCH_REPS")) : 3;
    if (pool_pass) {
        st = run_pooled(ctx, a, b, op, check, reps, &best);
        if (st) {
            fprintf(stderr, "%s (pool): %s\n", name, ctx->message);
            return 1;
        }
        printf("{\"bench\": \"csg_%s_%s_pool\", \"size\": %zu, \"seconds\": %.3f, \"throughput\": %.0f, "
               "\"peak_rss_mb\": %.1f}\n",
               name, op_name(op), a->nt + b->nt, best, (double)(a->nt + b->nt) / best, peak_rss_mb());
        fflush(stdout);
        return 0;
    }
    retries = 0;
    if (getenv("CSG_BENCH_STAGES"))
        ctx->progress = stage_cb;
    st = run_one(ctx, a, b, op, check, &cold, &coldcpu, &r);
    ctx->progress = NULL;
    best = cold;
    bestcpu = coldcpu;
    for (i = 0; i < reps && !st; i++) {
        long f0 = minor_faults();
        svam_csg_result_free(ctx, &r);
        st = run_one(ctx, a, b, op, check, &t, &cpu, &r);
        faults = minor_faults() - f0;
        best = i == 0 || t < best ? t : best;
        bestcpu = i == 0 || cpu < bestcpu ? cpu : bestcpu;
    }
    if (st) {
        fprintf(stderr, "%s: %s\n", name, ctx->message);
        return 1;
    }
    printf("{\"bench\": \"csg_%s_%s\", \"size\": %zu, \"seconds\": %.3f, \"cpu_seconds\": %.3f, "
           "\"cold_seconds\": %.3f, \"cold_cpu_seconds\": %.3f, \"throughput\": %.0f, "
           "\"out_triangles\": %zu, \"grid_step\": %g, \"retries\": %d, \"minor_faults\": %ld, "
           "\"peak_rss_mb\": %.1f}\n",
           name, op_name(op), a->nt + b->nt, best, bestcpu, cold, coldcpu,
           (double)(a->nt + b->nt) / best, r.mesh.nt, r.grid_step_used, retries, faults, peak_rss_mb());
    fflush(stdout);
    svam_csg_result_free(ctx, &r);
    if (!getenv("CSG_BENCH_NO_PEER"))
        run_peer(name, a, b, op_name(op));
    return 0;
}

/* UV sphere with about nt triangles */
static svam_status sphere(svam_ctx *ctx, const double c[3], double r, size_t nt, int flip, svam_mesh *m)
{
    int nv = (int)floor(sqrt((double)nt / 4.0)) + 1, nu = (int)(nt / (2 * (size_t)(nv - 1)));
    svam_status st = shape_sphere(ctx, c, r, nu, nv, m);
    size_t i;
    if (!st && flip)
        for (i = 0; i < m->nt; i++) {
            uint32_t t = m->T[3 * i + 1];
            m->T[3 * i + 1] = m->T[3 * i + 2];
            m->T[3 * i + 2] = t;
        }
    return st;
}

/* The cases named by which (a, b, c or all); the number that failed, or -1 when an input
 * could not be made. */
static int run_cases(svam_ctx *ctx, const char *which, int check)
{
    svam_mesh a, b, box;
    int fails = 0;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(&box, 0, sizeof box);
    if (!strcmp(which, "a") || !strcmp(which, "all")) {
        double c[3] = {0, 0, 0}, lo[3] = {-0.5, -0.6, -0.7}, hi[3] = {2, 2, 2};
        if (sphere(ctx, c, 1.0, 100000, 0, &a) || shape_box(ctx, lo, hi, &box))
            return -1;
        fails += run(ctx, "a_sphere100k_box", &a, &box, SVAM_CSG_INTERSECTION, check);
        svam_mesh_free(ctx, &a);
        svam_mesh_free(ctx, &box);
    }
    if (!strcmp(which, "b") || !strcmp(which, "all")) {
        double c0[3] = {0, 0, 0}, c1[3] = {0.6, 0.3, 0.2};
        int op;
        if (sphere(ctx, c0, 1.0, 200000, 0, &a) || sphere(ctx, c1, 1.0, 200000, 0, &b))
            return -1;
        for (op = 0; op < 3; op++)
            fails += run(ctx, "b_spheres200k", &a, &b, (svam_csg_op)op, check);
        svam_mesh_free(ctx, &a);
        svam_mesh_free(ctx, &b);
    }
    if (!strcmp(which, "c") || !strcmp(which, "all")) {
        double c[3] = {0, 0, 0}, lo[3] = {-2, -2, -2}, hi[3] = {0.1, 2, 0.05};
        int k;
        for (k = 0; k < 10; k++) {
            svam_mesh s;
            memset(&s, 0, sizeof s);
            if (sphere(ctx, c, 1.0 - 0.045 * k, 20000, k % 2, &s) || shape_append(ctx, &a, &s, 0))
                return -1;
            svam_mesh_free(ctx, &s);
        }
        if (shape_box(ctx, lo, hi, &box))
            return -1;
        fails += run(ctx, "c_nested10x20k_box", &a, &box, SVAM_CSG_INTERSECTION, check);
        svam_mesh_free(ctx, &a);
        svam_mesh_free(ctx, &box);
    }
    return fails;
}

int main(int argc, char **argv)
{
    const char *which = argc > 1 ? argv[1] : "all";
    int check = !(argc > 2 && !strcmp(argv[2], "--no-check-inputs"));
    int fails = 0;
    svam_ctx ctx;
    svam_ctx_init(&ctx);
    ctx.log = log_cb;
    for (pool_pass = 0; pool_pass < 2; pool_pass++) {
        int f = run_cases(&ctx, which, check);
        if (f < 0)
            return 2;
        fails += f;
    }
    return fails ? 1 : 0;
}
