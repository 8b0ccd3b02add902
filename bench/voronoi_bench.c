/* bench/voronoi_bench.c — Delaunay throughput (uniform and surface samples, or points
 * from a file) side by side with TetGen when the shim has it, and Voronoi-cell
 * extraction time. Prints one JSON line per figure.
 *   voronoi_bench [--n N] [--points FILE] [--only uniform|box|sphere|cylinder|cells]
 *                 [--no-tetgen]   (skip the TetGen runs: for quick iteration only)
 * Based on: nothing (measurement only). */
#define _XOPEN_SOURCE 700
#include "svam/voronoi.h"
#include "svam/tet.h"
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

/* CPU seconds of this process (who = RUSAGE_SELF) or of its waited-for children
 * (RUSAGE_CHILDREN: TetGen runs in a forked child). The machine may be shared, so CPU
 * time is the fairer figure; wall time is printed too. */
static double cpu_seconds(int who)
{
    struct rusage ru;
    getrusage(who, &ru);
    return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
           (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static double peak_rss_mb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0;
}

static uint64_t rs = 88172645463325252ull;
static double urand(void)
{
    rs ^= rs << 13;
    rs ^= rs >> 7;
    rs ^= rs << 17;
    return (double)(rs >> 11) / 9007199254740992.0;
}

/* Surface samples on a regular grid per face / parametrisation (the realistic, highly
 * degenerate case). */
static double *make_points(const char *kind, size_t n, size_t *out_n)
{
    double *P = malloc(3 * n * sizeof *P + 64);
    size_t c = 0, i;
    if (!strcmp(kind, "uniform")) {
        for (i = 0; i < 3 * n; i++)
            P[i] = urand();
        c = n;
    } else if (!strcmp(kind, "box")) {
        size_t m = (size_t)sqrt((double)n / 6.0), f, a, b;
        for (f = 0; f < 6; f++)
            for (a = 0; a < m; a++)
                for (b = 0; b < m && c < n; b++) {
                    double u = (double)a / (double)(m - 1), v = (double)b / (double)(m - 1);
                    double w = (double)(f & 1);
                    double *p = P + 3 * c++;
                    if (f < 2) { p[0] = w; p[1] = u; p[2] = v; }
                    else if (f < 4) { p[0] = u; p[1] = w; p[2] = v; }
                    else { p[0] = u; p[1] = v; p[2] = w; }
                }
    } else if (!strcmp(kind, "sphere")) {
        size_t m = (size_t)sqrt((double)n / 2.0), a, b;
        for (a = 0; a < m; a++)
            for (b = 0; b < 2 * m && c < n; b++) {
                double th = 3.14159265358979 * ((double)a + 0.5) / (double)m;
                double ph = 3.14159265358979 * (double)b / (double)m;
                double *p = P + 3 * c++;
                p[0] = sin(th) * cos(ph);
                p[1] = sin(th) * sin(ph);
                p[2] = cos(th);
            }
    } else { /* cylinder with caps on a polar grid */
        size_t m = (size_t)sqrt((double)n / 3.0), a, b;
        for (a = 0; a < m; a++)
            for (b = 0; b < 2 * m && c < n; b++) {
                double ph = 3.14159265358979 * (double)b / (double)m;
                double *p = P + 3 * c++;
                p[0] = cos(ph);
                p[1] = sin(ph);
                p[2] = 2.0 * (double)a / (double)(m - 1);
            }
        for (a = 1; a < m / 2; a++)
            for (b = 0; b < 2 * m && c + 1 < n; b++) {
                double r = (double)a / (double)(m / 2);
                double ph = 3.14159265358979 * (double)b / (double)m;
                double *p = P + 3 * c++;
                p[0] = r * cos(ph);
                p[1] = r * sin(ph);
                p[2] = 0;
                p = P + 3 * c++;
                p[0] = r * cos(ph);
                p[1] = r * sin(ph);
                p[2] = 2.0;
            }
    }
    *out_n = c;
    return P;
}

static double *read_points(const char *path, size_t *n)
{
    FILE *f = fopen(path, "r");
    size_t cap = 1024, c = 0;
    double *P = malloc(3 * cap * sizeof *P), x, y, z;
    if (!f)
        return NULL;
    while (fscanf(f, "%lf %lf %lf", &x, &y, &z) == 3) {
        if (c == cap) {
            cap *= 2;
            P = realloc(P, 3 * cap * sizeof *P);
        }
        P[3 * c] = x;
        P[3 * c + 1] = y;
        P[3 * c + 2] = z;
        c++;
    }
    fclose(f);
    *n = c;
    return P;
}

/* FNV-1a of the tets' vertex array: equal hashes across builds show that a change left the
 * triangulation (and its numbering) exactly as it was. */
static uint64_t tets_hash(const svam_delaunay *d)
{
    uint64_t h = 1469598103934665603ull;
    size_t i;
    for (i = 0; i < 4 * d->nt; i++) {
        h ^= d->T[i];
        h *= 1099511628211ull;
    }
    return h;
}

static void bench_delaunay(const char *name, const double *P, size_t n, int tetgen)
{
    svam_ctx ctx;
    svam_delaunay d;
    svam_status st;
    double t0, t1;
    double c0, c1;
    svam_ctx_init(&ctx);
    t0 = now();
    c0 = cpu_seconds(RUSAGE_SELF);
    st = svam_delaunay3d(&ctx, P, n, NULL, &d);
    c1 = cpu_seconds(RUSAGE_SELF);
    t1 = now();
    if (st) {
        fprintf(stderr, "delaunay failed: %s\n", ctx.message);
        return;
    }
    printf("{\"bench\":\"delaunay_%s\",\"size\":%zu,\"seconds\":%.4f,\"throughput\":%.0f,"
           "\"cpu_seconds\":%.4f,\"cpu_throughput\":%.0f,\"tets\":%zu,\"tets_hash\":\"%016llx\","
           "\"peak_rss_mb\":%.1f}\n",
           name, n, t1 - t0, (double)n / (t1 - t0), c1 - c0, (double)n / (c1 - c0), d.nt,
           (unsigned long long)tets_hash(&d), peak_rss_mb());
    fflush(stdout);
    svam_delaunay_free(&ctx, &d);
    if (tetgen && svam_tet_available()) {
        svam_tetmesh tm;
        memset(&tm, 0, sizeof tm);
        struct rusage ru;
        t0 = now();
        c0 = cpu_seconds(RUSAGE_CHILDREN);
        st = svam_tet_delaunay(&ctx, P, n, &tm);
        c1 = cpu_seconds(RUSAGE_CHILDREN);
        t1 = now();
        getrusage(RUSAGE_CHILDREN, &ru);
        if (!st)
            printf("{\"bench\":\"tetgen_delaunay_%s\",\"size\":%zu,\"seconds\":%.4f,"
                   "\"throughput\":%.0f,\"cpu_seconds\":%.4f,\"cpu_throughput\":%.0f,"
                   "\"tets\":%zu,\"peak_rss_mb\":%.1f,\"note\":\"TetGen runs in a forked "
                   "child (cpu and peak_rss_mb are the child's; seconds include the pipe)\"}\n",
                   name, n, t1 - t0, (double)n / (t1 - t0), c1 - c0, (double)n / (c1 - c0),
                   tm.nt, (double)ru.ru_maxrss / 1024.0);
        else
            fprintf(stderr, "tetgen failed: %s\n", ctx.message);
        svam_tetmesh_free(&ctx, &tm);
    }
}

/* A closed sphere-like mesh with about nt triangles (UV sphere). */
static void uv_sphere(double cx, double cy, double cz, double r, size_t nt, svam_mesh *m)
{
    size_t s = (size_t)sqrt((double)nt / 2.0), rings = s, segs = s, i, j, c = 0;
    m->nv = (rings - 1) * segs + 2;
    m->V = malloc(3 * m->nv * sizeof *m->V);
    m->nt = 2 * segs * (rings - 1);
    m->T = malloc(3 * m->nt * sizeof *m->T);
    m->V[0] = cx; m->V[1] = cy; m->V[2] = cz + r;
    for (i = 1; i < rings; i++)
        for (j = 0; j < segs; j++) {
            double th = 3.14159265358979 * (double)i / (double)rings;
            double ph = 2 * 3.14159265358979 * (double)j / (double)segs;
            double *p = m->V + 3 * (1 + (i - 1) * segs + j);
            p[0] = cx + r * sin(th) * cos(ph);
            p[1] = cy + r * sin(th) * sin(ph);
            p[2] = cz + r * cos(th);
        }
    m->V[3 * (m->nv - 1)] = cx; m->V[3 * (m->nv - 1) + 1] = cy;
    m->V[3 * (m->nv - 1) + 2] = cz - r;
    for (j = 0; j < segs; j++) {
        uint32_t a = (uint32_t)(1 + j), b = (uint32_t)(1 + (j + 1) % segs);
        m->T[c++] = 0; m->T[c++] = a; m->T[c++] = b;
    }
    for (i = 1; i + 1 < rings; i++)
        for (j = 0; j < segs; j++) {
            uint32_t a = (uint32_t)(1 + (i - 1) * segs + j), b = (uint32_t)(1 + (i - 1) * segs + (j + 1) % segs);
            uint32_t e = (uint32_t)(a + segs), f = (uint32_t)(b + segs);
            m->T[c++] = a; m->T[c++] = e; m->T[c++] = f;
            m->T[c++] = a; m->T[c++] = f; m->T[c++] = b;
        }
    for (j = 0; j < segs; j++) {
        uint32_t a = (uint32_t)(1 + (rings - 2) * segs + j), b = (uint32_t)(1 + (rings - 2) * segs + (j + 1) % segs);
        m->T[c++] = (uint32_t)(m->nv - 1); m->T[c++] = b; m->T[c++] = a;
    }
    m->nt = c / 3;
}

static void bench_cells(void)
{
    svam_ctx ctx;
    svam_mesh comp[6];
    svam_cells cells;
    svam_status st;
    double t0, t1;
    size_t i, ntri = 0;
    for (i = 0; i < 6; i++) {
        uv_sphere((double)(i % 3) * 3.0, (double)(i / 3) * 3.0, 0.3 * (double)i, 1.0, 20000, &comp[i]);
        ntri += comp[i].nt;
    }
    double c0, c1;
    svam_ctx_init(&ctx);
    t0 = now();
    c0 = cpu_seconds(RUSAGE_SELF);
    st = svam_voronoi_cells(&ctx, comp, 6, NULL, &cells);
    c1 = cpu_seconds(RUSAGE_SELF);
    t1 = now();
    if (st)
        fprintf(stderr, "cells failed: %s\n", ctx.message);
    else
        printf("{\"bench\":\"voronoi_cells_6x20k\",\"size\":%zu,\"seconds\":%.4f,"
               "\"throughput\":%.0f,\"cpu_seconds\":%.4f,\"sites\":%zu,\"tets\":%zu,"
               "\"cell_triangles\":%zu,\"spacing\":%.4g,\"peak_rss_mb\":%.1f}\n",
               ntri, t1 - t0, (double)ntri / (t1 - t0), c1 - c0, cells.nsites, cells.ntets,
               cells.nt, cells.spacing, peak_rss_mb());
    svam_cells_free(&ctx, &cells);
    for (i = 0; i < 6; i++) {
        free(comp[i].V);
        free(comp[i].T);
    }
}

int main(int argc, char **argv)
{
    size_t n = 1000000, m;
    const char *file = NULL, *only = NULL;
    const char *kinds[] = {"uniform", "box", "sphere", "cylinder"};
    int i, tetgen = 1;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--n") && i + 1 < argc)
            n = (size_t)strtoull(argv[++i], NULL, 10);
        else if (!strcmp(argv[i], "--points") && i + 1 < argc)
            file = argv[++i];
        else if (!strcmp(argv[i], "--only") && i + 1 < argc)
            only = argv[++i];
        else if (!strcmp(argv[i], "--no-tetgen"))
            tetgen = 0;
        else {
            fprintf(stderr, "usage: voronoi_bench [--n N] [--points FILE] [--only KIND] [--no-tetgen]\n");
            return 2;
        }
    }
    if (file) {
        double *P = read_points(file, &m);
        if (!P) {
            fprintf(stderr, "cannot read %s\n", file);
            return 1;
        }
        bench_delaunay("file", P, m, tetgen);
        free(P);
        return 0;
    }
    for (i = 0; i < 4; i++) {
        double *P;
        if (only && strcmp(only, kinds[i]))
            continue;
        P = make_points(kinds[i], n, &m);
        bench_delaunay(kinds[i], P, m, tetgen);
        free(P);
    }
    if (!only || !strcmp(only, "cells"))
        bench_cells();
    return 0;
}
