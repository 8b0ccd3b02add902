/* bench/predicates_bench.c — calls per second of the exact predicates on random input
 * (the floating-point filter decides), on exactly degenerate input with exact
 * differences (grid points: decided by stage B), on exactly degenerate input with inexact
 * differences (the full exact fall-back), of the symbolic perturbation on cospherical
 * lattice points, and of the triangle–triangle test. One JSON line per figure.
 *   predicates_bench [calls in millions, default 2] */
#define _XOPEN_SOURCE 700
#include "svam/predicates.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/resource.h>
#include <time.h>

#define NSETS 4096

static void figure(const char *name, long n, double s, double cpu, long zeros)
{
    printf("{\"bench\": \"predicates_%s\", \"size\": %ld, \"seconds\": %.3f, \"cpu_seconds\": "
           "%.3f, \"throughput\": %.0f, \"zero_results\": %ld, \"peak_rss_mb\": %.1f}\n",
           name, n, s, cpu, (double)n / (cpu > 0 ? cpu : s), zeros, bench_peak_rss_mb());
    fflush(stdout);
}

static unsigned long long rng_state = 12345;

static double urand(void) /* [-1, 1) */
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return ldexp((double)(rng_state >> 11), -52) - 1.0;
}

static int irand(int n) { return (int)((urand() + 1.0) * 0.5 * n); }

/* point sets: NSETS × 5 points */
static double pts[NSETS][5][3];

static void fill_random(void)
{
    int i, j, k;
    for (i = 0; i < NSETS; i++)
        for (j = 0; j < 5; j++)
            for (k = 0; k < 3; k++)
                pts[i][j][k] = urand();
}

/* grid points of a 4×4×4 box surface: full of coplanar and cospherical subsets */
static void fill_grid(void)
{
    int i, j, k;
    for (i = 0; i < NSETS; i++)
        for (j = 0; j < 5; j++) {
            int face = irand(6), u = irand(4), v = irand(4);
            double p[3];
            p[face % 3] = (face < 3) ? 0 : 3;
            p[(face + 1) % 3] = u;
            p[(face + 2) % 3] = v;
            for (k = 0; k < 3; k++)
                pts[i][j][k] = p[k] * 0.1 + 1.0; /* inexact scale, exact differences */
        }
}

/* signed permutations of one random point: exactly cospherical, inexact differences */
static void fill_signed_perms(void)
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int i, j, k;
    for (i = 0; i < NSETS; i++) {
        double v[3];
        for (k = 0; k < 3; k++)
            v[k] = ldexp(urand(), irand(6) - 3);
        for (j = 0; j < 5; j++) {
            int code = irand(48);
            for (k = 0; k < 3; k++)
                pts[i][j][k] = ((code >> (k + 3)) & 1 ? -1.0 : 1.0) * v[perm[code % 6][k]];
        }
    }
}

/* the 8 cube corners with random ids: every 5-subset is cospherical */
static void fill_cube_corners(void)
{
    int i, j;
    for (i = 0; i < NSETS; i++)
        for (j = 0; j < 5; j++) {
            int c = (i + 3 * j) % 8;
            pts[i][j][0] = c & 1, pts[i][j][1] = (c >> 1) & 1, pts[i][j][2] = (c >> 2) & 1;
        }
}

typedef long (*kernel)(long calls);

static long k_orient3d(long calls)
{
    long i, z = 0;
    for (i = 0; i < calls; i++) {
        double(*p)[3] = pts[i % NSETS];
        z += svam_orient3d(p[0], p[1], p[2], p[3]) == 0.0;
    }
    return z;
}

static long k_insphere(long calls)
{
    long i, z = 0;
    for (i = 0; i < calls; i++) {
        double(*p)[3] = pts[i % NSETS];
        z += svam_insphere(p[0], p[1], p[2], p[3], p[4]) == 0.0;
    }
    return z;
}

static long k_insphere_sos(long calls)
{
    long i, z = 0;
    for (i = 0; i < calls; i++) {
        double(*p)[3] = pts[i % NSETS];
        const double *q[5];
        uint64_t id[5];
        int j;
        for (j = 0; j < 5; j++) {
            q[j] = p[j];
            id[j] = (uint64_t)((i * 7 + j * 13) % 101) + 101u * (uint64_t)j;
        }
        z += svam_insphere_sos(q, id) == 0;
    }
    return z;
}

static long k_orient2d(long calls)
{
    long i, z = 0;
    for (i = 0; i < calls; i++) {
        double(*p)[3] = pts[i % NSETS];
        z += svam_orient2d(p[0], p[1], p[2]) == 0.0;
    }
    return z;
}

static long k_incircle(long calls)
{
    long i, z = 0;
    for (i = 0; i < calls; i++) {
        double(*p)[3] = pts[i % NSETS];
        z += svam_incircle(p[0], p[1], p[2], p[3]) == 0.0;
    }
    return z;
}

static long k_tri_tri(long calls)
{
    long i, z = 0;
    for (i = 0; i < calls; i++) {
        double(*p)[3] = pts[i % NSETS];
        double(*q)[3] = pts[(i * 7 + 1) % NSETS];
        const double *a[3], *b[3];
        a[0] = p[0], a[1] = p[1], a[2] = p[2];
        b[0] = q[0], b[1] = q[1], b[2] = q[2];
        z += svam_tri_tri_intersect(a, b) == 0;
    }
    return z;
}

static void run(const char *name, kernel k, long calls)
{
    double t0 = bench_now(), c0 = bench_process_cpu_seconds();
    long z = k(calls);
    figure(name, calls, bench_now() - t0, bench_process_cpu_seconds() - c0, z);
}

int main(int argc, char **argv)
{
    long calls = (long)(1e6 * (argc > 1 ? atof(argv[1]) : 2.0));
    if (calls <= 0) {
        fprintf(stderr, "usage: predicates_bench [calls in millions]\n");
        return 2;
    }
    fill_random();
    run("orient2d_random", k_orient2d, calls);
    run("orient3d_random", k_orient3d, calls);
    run("incircle_random", k_incircle, calls);
    run("insphere_random", k_insphere, calls);
    run("tri_tri_random", k_tri_tri, calls);
    fill_grid();
    run("orient3d_box_grid", k_orient3d, calls);
    run("insphere_box_grid", k_insphere, calls);
    run("insphere_sos_box_grid", k_insphere_sos, calls);
    fill_signed_perms();
    run("orient2d_cocircular_inexact_diffs", k_orient2d, calls / 4);
    run("incircle_cocircular_inexact_diffs", k_incircle, calls / 10);
    run("insphere_cospherical_inexact_diffs", k_insphere, calls / 40);
    fill_cube_corners();
    run("insphere_sos_cube_corners", k_insphere_sos, calls);
    return 0;
}
