/* bench/bench_util.h — helpers shared by the bench programs: wall clock, CPU seconds,
 * peak memory and the JSON line every figure is printed as
 * {"bench":..,"size":..,"seconds":..,"throughput":..,"peak_rss_mb":.., extra fields}.
 * Based on: POSIX clock_gettime and getrusage. The including file defines
 * _XOPEN_SOURCE 700 before any include. */
#ifndef SVAM_BENCH_UTIL_H
#define SVAM_BENCH_UTIL_H

#include <stdio.h>
#include <sys/resource.h>
#include <time.h>

/* Monotonic wall-clock seconds. */
static inline double bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static inline double bench_tv(struct timeval t)
{
    return (double)t.tv_sec + 1e-6 * (double)t.tv_usec;
}

/* CPU seconds (user + system) of this process alone. */
static inline double bench_process_cpu_seconds(void)
{
    struct rusage self;
    getrusage(RUSAGE_SELF, &self);
    return bench_tv(self.ru_utime) + bench_tv(self.ru_stime);
}

/* CPU seconds of this process and its waited-for children (TetGen runs in a child):
 * the figure that stays meaningful on a loaded machine. */
static inline double bench_cpu_seconds(void)
{
    struct rusage self, kids;
    getrusage(RUSAGE_SELF, &self);
    getrusage(RUSAGE_CHILDREN, &kids);
    return bench_tv(self.ru_utime) + bench_tv(self.ru_stime) + bench_tv(kids.ru_utime) +
           bench_tv(kids.ru_stime);
}

/* Peak resident set of this process (who = RUSAGE_SELF) or of the largest waited-for
 * child (RUSAGE_CHILDREN), MB. Linux reports ru_maxrss in KiB. */
static inline double bench_rss_mb(int who)
{
    struct rusage u;
    getrusage(who, &u);
    return (double)u.ru_maxrss / 1024.0;
}

/* The larger of this process's and its children's peaks. */
static inline double bench_peak_rss_mb(void)
{
    double self = bench_rss_mb(RUSAGE_SELF), kids = bench_rss_mb(RUSAGE_CHILDREN);
    return self > kids ? self : kids;
}

/* One JSON line: bench_json_begin, any bench_json_num / bench_json_str, bench_json_end.
 * Names are printed as given (no escaping: keep them plain ASCII). */
static inline void bench_json_begin(const char *bench, double size, double seconds, double throughput)
{
    printf("{\"bench\":\"%s\",\"size\":%.0f,\"seconds\":%.4f,\"throughput\":%.6g,\"peak_rss_mb\":%.1f",
           bench, size, seconds, throughput, bench_peak_rss_mb());
}

static inline void bench_json_num(const char *key, double value)
{
    printf(",\"%s\":%.6g", key, value);
}

static inline void bench_json_str(const char *key, const char *value)
{
    printf(",\"%s\":\"%s\"", key, value);
}

static inline void bench_json_end(void)
{
    printf("}\n");
    fflush(stdout);
}

#endif
