/* tet/tet_run.c — runs TetGen isolated in a forked child that streams the mesh back
 * through a pipe (or, for benchmarks, in this process), and copies it into
 * ctx-allocated arrays. Based on: POSIX fork/pipe/poll/waitpid (IEEE 1003.1-2008); the
 * child/pipe protocol is svam's own. */
#define _XOPEN_SOURCE 700
#include "internal.h"
#include "core/internal.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#define SVAM__TG_MAGIC 0x73746731u /* "stg1" */
#define SVAM__TG_TAIL 2048         /* bytes of TetGen's output kept for messages */
#define SVAM__TG_SEGMENTS 6

/* ---- raw results ------------------------------------------------------------------ */

void svam__tg_raw_free(svam_ctx *ctx, svam__tg_raw *r)
{
    svam__free(ctx, r->V);
    svam__free(ctx, r->T);
    svam__free(ctx, r->attr);
    svam__free(ctx, r->N);
    svam__free(ctx, r->F);
    svam__free(ctx, r->fmarker);
    memset(r, 0, sizeof *r);
}

svam_status svam__tg_raw_alloc(svam_ctx *ctx, svam__tg_raw *r, int has_attr, int has_neighbors,
                               int has_fmarker)
{
    r->V = (double *)svam__malloc_array(ctx, r->nv, 3 * sizeof(double));
    r->T = (int32_t *)svam__malloc_array(ctx, r->nt, 4 * sizeof(int32_t));
    r->F = (int32_t *)svam__malloc_array(ctx, r->nf, 3 * sizeof(int32_t));
    if (has_attr)
        r->attr = (double *)svam__malloc_array(ctx, r->nt, sizeof(double));
    if (has_neighbors)
        r->N = (int32_t *)svam__malloc_array(ctx, r->nt, 4 * sizeof(int32_t));
    if (has_fmarker)
        r->fmarker = (int32_t *)svam__malloc_array(ctx, r->nf, sizeof(int32_t));
    if (!r->V || !r->T || !r->F || (has_attr && !r->attr) || (has_neighbors && !r->N) ||
        (has_fmarker && !r->fmarker)) {
        svam__tg_raw_free(ctx, r);
        return svam__nomem(ctx, "TetGen result");
    }
    return SVAM_OK;
}

/* The pieces of a raw result in the order the child sends them. */
typedef struct segment {
    void *ptr;
    size_t bytes;
} segment;

static size_t raw_segments(const svam__tg_raw *r, segment seg[SVAM__TG_SEGMENTS])
{
    size_t n = 0;
    seg[n].ptr = r->V, seg[n++].bytes = r->nv * 3 * sizeof(double);
    seg[n].ptr = r->T, seg[n++].bytes = r->nt * 4 * sizeof(int32_t);
    if (r->attr)
        seg[n].ptr = r->attr, seg[n++].bytes = r->nt * sizeof(double);
    if (r->N)
        seg[n].ptr = r->N, seg[n++].bytes = r->nt * 4 * sizeof(int32_t);
    seg[n].ptr = r->F, seg[n++].bytes = r->nf * 3 * sizeof(int32_t);
    if (r->fmarker)
        seg[n].ptr = r->fmarker, seg[n++].bytes = r->nf * sizeof(int32_t);
    return n;
}

/* ---- in-process ------------------------------------------------------------------- */

typedef struct copy_sink {
    svam_ctx *ctx;
    svam__tg_raw *raw;
    size_t max_tets;
    svam_status status;
} copy_sink;

/* TetGen's int is the same width as int32_t on every platform svam builds on; the
 * copy goes element by element so that nothing depends on it. */
static void copy_ints(int32_t *dst, const int *src, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        dst[i] = (int32_t)src[i];
}

static int copy_view(void *user, const svam__tg_view *v)
{
    copy_sink *s = (copy_sink *)user;
    svam__tg_raw *r = s->raw;
    if (v->nt > 0 && (size_t)v->nt > s->max_tets) {
        s->status = svam__fail(s->ctx, SVAM_E_LIMIT, "TetGen made %ld tets, more than the limit of %lu",
                               v->nt, (unsigned long)s->max_tets);
        return 1;
    }
    r->nv = (size_t)v->nv, r->nt = (size_t)v->nt, r->nf = (size_t)v->nf;
    s->status = svam__tg_raw_alloc(s->ctx, r, v->attr != NULL, v->N != NULL, v->fmarker != NULL);
    if (s->status != SVAM_OK)
        return 1;
    memcpy(r->V, v->V, r->nv * 3 * sizeof(double));
    copy_ints(r->T, v->T, r->nt * 4);
    if (v->attr)
        memcpy(r->attr, v->attr, r->nt * sizeof(double));
    if (v->N)
        copy_ints(r->N, v->N, r->nt * 4);
    copy_ints(r->F, v->F, r->nf * 3);
    if (v->fmarker)
        copy_ints(r->fmarker, v->fmarker, r->nf);
    return 0;
}

static svam_status run_in_process(svam_ctx *ctx, const svam__tg_job *job, svam__tg_raw *raw)
{
    char msg[256] = "", sw[200];
    copy_sink s;
    int rc;
    s.ctx = ctx, s.raw = raw, s.max_tets = job->max_tets, s.status = SVAM_OK;
    snprintf(sw, sizeof sw, "Q%s", job->switches); /* nothing may print in the host */
    rc = svam__tetgen_run(job->in, sw, copy_view, &s, msg, sizeof msg);
    if (rc == SVAM__TG_OK)
        return SVAM_OK;
    svam__tg_raw_free(ctx, raw);
    if (rc == SVAM__TG_SINK)
        return s.status;
    if (rc == SVAM__TG_NOMEM)
        return svam__fail(ctx, SVAM_E_NOMEM, "%s on %s", msg, job->what);
    if (rc == SVAM__TG_NOTETGEN)
        return svam__fail(ctx, SVAM_E_UNSUPPORTED, "%s", msg);
    return svam__fail(ctx, SVAM_E_TETGEN, "%s on %s", msg, job->what);
}

/* ---- the child -------------------------------------------------------------------- */

typedef struct tg_header {
    uint32_t magic;
    int32_t status;            /* SVAM__TG_* */
    int64_t nv, nt, nf;
    int32_t has_attr, has_neighbors, has_fmarker;
    char msg[256];
} tg_header;

static int write_all(int fd, const void *p, size_t n)
{
    const char *c = (const char *)p;
    while (n > 0) {
        ssize_t w = write(fd, c, n);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0)
            return -1;
        c += w;
        n -= (size_t)w;
    }
    return 0;
}

/* Ints go out as int32_t in chunks so that the child needs no allocation. */
static int write_ints(int fd, const int *src, size_t n)
{
    int32_t buf[1024];
    size_t i = 0;
    while (i < n) {
        size_t k, m = n - i < 1024 ? n - i : 1024;
        for (k = 0; k < m; k++)
            buf[k] = (int32_t)src[i + k];
        if (write_all(fd, buf, m * sizeof(int32_t)) != 0)
            return -1;
        i += m;
    }
    return 0;
}

static int pipe_view(void *user, const svam__tg_view *v)
{
    int fd = *(int *)user;
    tg_header h;
    size_t nv = (size_t)v->nv, nt = (size_t)v->nt, nf = (size_t)v->nf;
    memset(&h, 0, sizeof h);
    h.magic = SVAM__TG_MAGIC;
    h.status = SVAM__TG_OK;
    h.nv = v->nv, h.nt = v->nt, h.nf = v->nf;
    h.has_attr = v->attr != NULL, h.has_neighbors = v->N != NULL, h.has_fmarker = v->fmarker != NULL;
    if (write_all(fd, &h, sizeof h) || write_all(fd, v->V, nv * 3 * sizeof(double)) ||
        write_ints(fd, v->T, nt * 4) ||
        (v->attr && write_all(fd, v->attr, nt * sizeof(double))) ||
        (v->N && write_ints(fd, v->N, nt * 4)) || write_ints(fd, v->F, nf * 3) ||
        (v->fmarker && write_ints(fd, v->fmarker, nf)))
        return 1;
    return 0;
}

/* AddressSanitizer maps terabytes of shadow memory and dies, deadlocked in its own
 * symbolizer (seen with gcc 12), when an address-space limit makes one of its mmaps fail:
 * in such builds the limit is left to the tet count. */
#if defined(__SANITIZE_ADDRESS__)
#define SVAM_ADDRESS_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SVAM_ADDRESS_SANITIZER 1
#endif
#endif
#ifndef SVAM_ADDRESS_SANITIZER
#define SVAM_ADDRESS_SANITIZER 0
#endif

/* If memory runs out it should be TetGen that dies, not the host: volunteer to the
 * Linux OOM killer (elsewhere the file does not exist and nothing happens), and apply
 * the caller's address-space limit. */
static void limit_child(size_t max_memory_mb)
{
    static const char most[] = "1000";
    int fd = open("/proc/self/oom_score_adj", O_WRONLY);
    if (fd >= 0) {
        if (write(fd, most, sizeof most - 1) < 0) {
            /* not allowed: no matter */
        }
        close(fd);
    }
    if (max_memory_mb > 0 && !SVAM_ADDRESS_SANITIZER) {
        struct rlimit rl;
        rl.rlim_cur = rl.rlim_max = (rlim_t)max_memory_mb * 1024 * 1024;
        setrlimit(RLIMIT_AS, &rl);
    }
}

static void child_main(const svam__tg_job *job, int data_fd, int log_fd)
{
    static const int crash_signals[] = {SIGSEGV, SIGABRT, SIGBUS, SIGFPE, SIGILL};
    tg_header h;
    size_t i;
    int rc;
    /* A host's crash handlers must not run in (or hide the death of) the child. */
    for (i = 0; i < sizeof crash_signals / sizeof crash_signals[0]; i++)
        signal(crash_signals[i], SIG_DFL);
    signal(SIGPIPE, SIG_IGN);
    dup2(log_fd, STDOUT_FILENO);
    dup2(log_fd, STDERR_FILENO);
    setvbuf(stdout, NULL, _IONBF, 0);
    limit_child(job->max_memory_mb);
    if (job->debug_fault == 1)
        raise(SIGSEGV);
    if (job->debug_fault == 2) /* the death TetGen aborting would give */
        raise(SIGABRT);
    if (job->debug_fault == 3)
        _exit(3);
    memset(&h, 0, sizeof h);
    rc = svam__tetgen_run(job->in, job->switches, pipe_view, &data_fd, h.msg, sizeof h.msg);
    if (rc != SVAM__TG_OK && rc != SVAM__TG_SINK) {
        h.magic = SVAM__TG_MAGIC;
        h.status = rc;
        write_all(data_fd, &h, sizeof h);
    }
    _exit(rc == SVAM__TG_OK ? 0 : 20 + rc);
}

/* ---- the parent ------------------------------------------------------------------- */

typedef struct tg_reader {
    tg_header h;
    int have_header;
    segment seg[SVAM__TG_SEGMENTS + 1];
    size_t nseg, cur;
    char tail[SVAM__TG_TAIL]; /* last bytes TetGen printed */
    size_t tail_len;
} tg_reader;

static void tail_append(tg_reader *rd, const char *buf, size_t n)
{
    if (n >= SVAM__TG_TAIL) {
        memcpy(rd->tail, buf + n - SVAM__TG_TAIL, SVAM__TG_TAIL);
        rd->tail_len = SVAM__TG_TAIL;
        return;
    }
    if (rd->tail_len + n > SVAM__TG_TAIL) {
        size_t drop = rd->tail_len + n - SVAM__TG_TAIL;
        memmove(rd->tail, rd->tail + drop, rd->tail_len - drop);
        rd->tail_len -= drop;
    }
    memcpy(rd->tail + rd->tail_len, buf, n);
    rd->tail_len += n;
}

static int contains(const char *s, size_t n, const char *word)
{
    size_t k, w = strlen(word);
    for (k = 0; k + w <= n; k++)
        if (memcmp(s + k, word, w) == 0)
            return 1;
    return 0;
}

/* TetGen's most telling line: the last one mentioning an error, else the last line. */
static void tail_line(const tg_reader *rd, char *out, size_t outsize)
{
    size_t i = 0, best_s = 0, best_e = 0, last_s = 0, last_e = 0, k, o = 0;
    while (i < rd->tail_len) {
        size_t s = i, e;
        while (i < rd->tail_len && rd->tail[i] != '\n')
            i++;
        e = i++;
        while (s < e && (rd->tail[s] == ' ' || rd->tail[s] == '\t' || rd->tail[s] == '\r'))
            s++;
        if (e == s)
            continue;
        last_s = s, last_e = e;
        if (contains(rd->tail + s, e - s, "rror") || contains(rd->tail + s, e - s, "ntersect"))
            best_s = s, best_e = e;
    }
    if (best_e == best_s)
        best_s = last_s, best_e = last_e;
    for (k = best_s; k < best_e && o + 1 < outsize; k++)
        out[o++] = (rd->tail[k] >= 32 && rd->tail[k] < 127) ? rd->tail[k] : ' ';
    if (outsize)
        out[o] = '\0';
}

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGSEGV: return "SIGSEGV";
    case SIGABRT: return "SIGABRT";
    case SIGBUS: return "SIGBUS";
    case SIGFPE: return "SIGFPE";
    case SIGILL: return "SIGILL";
    case SIGKILL: return "SIGKILL";
    case SIGTERM: return "SIGTERM";
    case SIGXCPU: return "SIGXCPU";
    default: return "signal";
    }
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The header arrived: check it and set up the array segments. */
static svam_status on_header(svam_ctx *ctx, const svam__tg_job *job, tg_reader *rd, svam__tg_raw *raw)
{
    tg_header *h = &rd->h;
    h->msg[sizeof h->msg - 1] = '\0';
    if (h->magic != SVAM__TG_MAGIC || h->nv < 0 || h->nt < 0 || h->nf < 0)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen's child process sent a corrupt header for %s", job->what);
    if (h->status != SVAM__TG_OK)
        return SVAM_OK; /* judged when the child has ended */
    if ((uint64_t)h->nt > (uint64_t)job->max_tets)
        return svam__fail(ctx, SVAM_E_LIMIT, "TetGen made %lld tets for %s, more than the limit of %lu",
                          (long long)h->nt, job->what, (unsigned long)job->max_tets);
    raw->nv = (size_t)h->nv, raw->nt = (size_t)h->nt, raw->nf = (size_t)h->nf;
    if (svam__tg_raw_alloc(ctx, raw, h->has_attr != 0, h->has_neighbors != 0, h->has_fmarker != 0) !=
        SVAM_OK)
        return SVAM_E_NOMEM;
    rd->nseg = raw_segments(raw, rd->seg);
    rd->cur = 0;
    return SVAM_OK;
}

static void skip_empty(tg_reader *rd)
{
    while (rd->cur < rd->nseg && rd->seg[rd->cur].bytes == 0)
        rd->cur++;
}

/* Read whatever is available on the data pipe into the current segment. */
static svam_status read_data(svam_ctx *ctx, const svam__tg_job *job, tg_reader *rd, svam__tg_raw *raw,
                             int fd, int *eof)
{
    char scratch[4096];
    char *dst = scratch;
    size_t want = sizeof scratch;
    ssize_t got;
    if (rd->cur < rd->nseg)
        dst = (char *)rd->seg[rd->cur].ptr, want = rd->seg[rd->cur].bytes;
    got = read(fd, dst, want);
    if (got < 0)
        return (errno == EINTR || errno == EAGAIN) ? SVAM_OK
                                                   : svam__fail(ctx, SVAM_E_TETGEN, "reading TetGen's result failed: %s", strerror(errno));
    if (got == 0) {
        *eof = 1;
        return SVAM_OK;
    }
    if (rd->cur >= rd->nseg)
        return SVAM_OK; /* bytes after the end of the protocol: ignored */
    rd->seg[rd->cur].ptr = (char *)rd->seg[rd->cur].ptr + got;
    rd->seg[rd->cur].bytes -= (size_t)got;
    skip_empty(rd);
    if (!rd->have_header && rd->cur == rd->nseg) {
        svam_status st;
        rd->have_header = 1;
        rd->nseg = rd->cur = 0;
        st = on_header(ctx, job, rd, raw);
        skip_empty(rd);
        return st;
    }
    return SVAM_OK;
}

static void read_log(tg_reader *rd, int fd, int *eof)
{
    char buf[SVAM__TG_TAIL];
    ssize_t got = read(fd, buf, sizeof buf);
    if (got < 0 && (errno == EINTR || errno == EAGAIN))
        return;
    if (got <= 0) {
        *eof = 1;
        return;
    }
    tail_append(rd, buf, (size_t)got);
}

/* Pump both pipes until the child closes them, a limit is hit or the caller cancels. */
static svam_status pump(svam_ctx *ctx, const svam__tg_job *job, tg_reader *rd, svam__tg_raw *raw,
                        int data_fd, int log_fd)
{
    double start = now_seconds(), next_poll = start + 0.1;
    double deadline = job->max_seconds > 0 ? start + job->max_seconds : 0;
    int data_eof = 0, log_eof = 0;
    while (!data_eof || !log_eof) {
        struct pollfd p[2];
        int np = 0, timeout = 100, r, i;
        svam_status st;
        if (!data_eof)
            p[np].fd = data_fd, p[np].events = POLLIN, p[np++].revents = 0;
        if (!log_eof)
            p[np].fd = log_fd, p[np].events = POLLIN, p[np++].revents = 0;
        r = poll(p, (nfds_t)np, timeout);
        if (r < 0 && errno != EINTR)
            return svam__fail(ctx, SVAM_E_TETGEN, "waiting for TetGen failed: %s", strerror(errno));
        for (i = 0; r > 0 && i < np; i++) {
            if (!p[i].revents)
                continue;
            if (p[i].fd == log_fd) {
                read_log(rd, log_fd, &log_eof);
                continue;
            }
            st = read_data(ctx, job, rd, raw, data_fd, &data_eof);
            if (st != SVAM_OK)
                return st;
        }
        if (deadline > 0 && now_seconds() > deadline)
            return svam__fail(ctx, SVAM_E_LIMIT, "TetGen took longer than the limit of %g s on %s",
                              job->max_seconds, job->what);
        if (now_seconds() >= next_poll) { /* the caller may cancel; at most 10 times a second */
            st = svam__progress(ctx, "tetgen", 0.0);
            if (st != SVAM_OK)
                return st;
            next_poll = now_seconds() + 0.1;
        }
    }
    return SVAM_OK;
}

static pid_t wait_child(pid_t pid, int *wstatus)
{
    pid_t r;
    do
        r = waitpid(pid, wstatus, 0);
    while (r < 0 && errno == EINTR);
    return r;
}

/* How the child ended, as a status and a message. */
static svam_status judge(svam_ctx *ctx, const svam__tg_job *job, const tg_reader *rd, int wstatus)
{
    char said[200] = "", tail[300] = "";
    tail_line(rd, said, sizeof said);
    if (job->max_memory_mb > 0)
        snprintf(tail, sizeof tail, " (limited to %lu MiB)", (unsigned long)job->max_memory_mb);
    if (said[0])
        snprintf(tail + strlen(tail), sizeof tail - strlen(tail), "; TetGen's last output: \"%s\"", said);
    if (WIFSIGNALED(wstatus) && WTERMSIG(wstatus) == SIGKILL)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen was killed (signal 9, SIGKILL: out of memory?) on %s%s",
                          job->what, tail);
    if (WIFSIGNALED(wstatus))
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen crashed (signal %d, %s) on %s%s", WTERMSIG(wstatus),
                          signal_name(WTERMSIG(wstatus)), job->what, tail);
    if (rd->have_header && rd->h.status == SVAM__TG_NOMEM && job->max_memory_mb > 0)
        return svam__fail(ctx, SVAM_E_LIMIT, "%s on %s%s", rd->h.msg, job->what, tail);
    if (rd->have_header && rd->h.status == SVAM__TG_NOMEM)
        return svam__fail(ctx, SVAM_E_NOMEM, "%s on %s%s", rd->h.msg, job->what, tail);
    if (rd->have_header && rd->h.status != SVAM__TG_OK)
        return svam__fail(ctx, SVAM_E_TETGEN, "%s on %s%s", rd->h.msg, job->what, tail);
    if (!WIFEXITED(wstatus) || WEXITSTATUS(wstatus) != 0)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen's child process exited with status %d on %s%s",
                          WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1, job->what, tail);
    if (!rd->have_header || rd->cur < rd->nseg)
        return svam__fail(ctx, SVAM_E_TETGEN, "TetGen's child process ended before sending the whole mesh of %s%s",
                          job->what, tail);
    return SVAM_OK;
}

static svam_status run_isolated(svam_ctx *ctx, const svam__tg_job *job, svam__tg_raw *raw)
{
    int data[2], logp[2], wstatus = 0;
    pid_t pid;
    svam_status st;
    tg_reader *rd = (tg_reader *)svam__calloc(ctx, 1, sizeof *rd);
    if (!rd)
        return svam__nomem(ctx, "TetGen reader");
    if (pipe(data) != 0) {
        svam__free(ctx, rd);
        return svam__fail(ctx, SVAM_E_TETGEN, "cannot create a pipe for TetGen: %s", strerror(errno));
    }
    if (pipe(logp) != 0) {
        close(data[0]), close(data[1]);
        svam__free(ctx, rd);
        return svam__fail(ctx, SVAM_E_TETGEN, "cannot create a pipe for TetGen: %s", strerror(errno));
    }
    fflush(NULL); /* buffered host output must not be written twice */
    pid = fork();
    if (pid == 0) {
        close(data[0]), close(logp[0]);
        child_main(job, data[1], logp[1]);
    }
    close(data[1]), close(logp[1]);
    if (pid < 0) {
        close(data[0]), close(logp[0]);
        svam__free(ctx, rd);
        return svam__fail(ctx, SVAM_E_TETGEN, "cannot start a process for TetGen: %s", strerror(errno));
    }
    rd->seg[0].ptr = &rd->h, rd->seg[0].bytes = sizeof rd->h, rd->nseg = 1;
    st = pump(ctx, job, rd, raw, data[0], logp[0]);
    if (st != SVAM_OK)
        kill(pid, SIGKILL);
    close(data[0]), close(logp[0]);
    if (wait_child(pid, &wstatus) < 0) {
        /* a host that ignores SIGCHLD has its children reaped for it: a complete
         * result is then as good as an exit status of 0 */
        if (errno == ECHILD && rd->have_header && rd->h.status == SVAM__TG_OK && rd->cur == rd->nseg)
            wstatus = 0;
        else if (st == SVAM_OK)
            st = svam__fail(ctx, SVAM_E_TETGEN, "lost TetGen's child process: %s", strerror(errno));
    }
    if (st == SVAM_OK)
        st = judge(ctx, job, rd, wstatus);
    svam__free(ctx, rd);
    if (st != SVAM_OK)
        svam__tg_raw_free(ctx, raw);
    return st;
}

#ifndef SVAM_HAVE_TETGEN
int svam__tetgen_run(const svam__tg_input *in, const char *switches, svam__tg_sink sink, void *user,
                     char *msg, size_t msgsize)
{
    (void)in, (void)switches, (void)sink, (void)user;
    if (msgsize)
        snprintf(msg, msgsize, "svam was built without TetGen");
    return SVAM__TG_NOTETGEN;
}
#endif

svam_status svam__tg_execute(svam_ctx *ctx, const svam__tg_job *job, svam__tg_raw *raw)
{
    memset(raw, 0, sizeof *raw);
    return job->isolate ? run_isolated(ctx, job, raw) : run_in_process(ctx, job, raw);
}
