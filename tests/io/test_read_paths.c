/* tests/io/test_read_paths.c — the readers' less travelled paths: a format forced by the
 * caller is parsed as that format only (and refused with the format's own message), a
 * zip is named as such, and a stream (a pipe, no size known in advance) is read like a
 * regular file and stopped at the byte limit. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "svam/io.h"
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

typedef struct forced_case {
    svam_mesh_format fmt;
    const char *data;
    size_t size;
    svam_status want;
    const char *says;
} forced_case;

TEST(io_forced_format_is_parsed_as_that_format_only)
{
    static const char tri_obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    static const char nul_text[] = "solid x\n\0facet normal 0 0 1\n";
    static const char zip[] = "PK\3\4 not a mesh, a zip archive header";
    const forced_case cases[] = {
        /* a valid OBJ is still not a binary STL */
        {SVAM_FORMAT_STL_BINARY, tri_obj, sizeof tri_obj - 1, SVAM_E_PARSE,
         "x.bin: truncated binary STL: 32 bytes, shorter than the 84-byte header"},
        {SVAM_FORMAT_STL_ASCII, nul_text, sizeof nul_text - 1, SVAM_E_PARSE, "contains NUL"},
        {SVAM_FORMAT_3MF, tri_obj, sizeof tri_obj - 1, SVAM_E_UNSUPPORTED, "3MF is not supported"},
        {(svam_mesh_format)99, tri_obj, sizeof tri_obj - 1, SVAM_E_INVALID_ARG, "unknown mesh format 99"},
        {SVAM_FORMAT_AUTO, zip, sizeof zip - 1, SVAM_E_UNSUPPORTED, "a zip archive"},
        {SVAM_FORMAT_AUTO, NULL, 5, SVAM_E_INVALID_ARG, "NULL data"},
    };
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    size_t i;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < N_CASES(cases); i++) {
        CHECK_STATUS(svam_io_read_mesh_memory(&ctx, cases[i].data, cases[i].size, "x.bin",
                                              cases[i].fmt, NULL, &m),
                     cases[i].want);
        CHECK_MSG(strstr(ctx.message, cases[i].says) != NULL, "case %lu: '%s'",
                  (unsigned long)i, ctx.message);
        CHECK(m.nv == 0 && m.nt == 0 && m.V == NULL && m.T == NULL);
    }
    /* the same OBJ parses when OBJ is what the caller forced */
    CHECK_STATUS(svam_io_read_mesh_memory(&ctx, tri_obj, sizeof tri_obj - 1, "x.bin",
                                          SVAM_FORMAT_OBJ, NULL, &m),
                 SVAM_OK);
    CHECK(m.nv == 3 && m.nt == 1);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* A child writes a padded one-triangle OBJ of `bytes` bytes into a pipe; returns the read
 * end's path in path and the child's pid. */
static pid_t pipe_obj(size_t bytes, char *path, size_t path_size, int *read_fd)
{
    static const char tail[] = "v 0.5 0 0\nv 1 0.25 0\nv 0 1 0.125\nf 1 2 3\n";
    int fd[2];
    pid_t pid;
    if (pipe(fd) != 0)
        return -1;
    pid = fork();
    if (pid == 0) {
        char line[80];
        size_t done = 0;
        signal(SIGPIPE, SIG_IGN); /* the reader may stop at its limit */
        close(fd[0]);
        memset(line, 'x', sizeof line);
        line[0] = '#', line[sizeof line - 1] = '\n';
        while (done + sizeof line + sizeof tail <= bytes) {
            if (write(fd[1], line, sizeof line) != (ssize_t)sizeof line)
                _exit(1);
            done += sizeof line;
        }
        if (write(fd[1], tail, sizeof tail - 1) != (ssize_t)(sizeof tail - 1))
            _exit(1);
        _exit(0);
    }
    close(fd[1]);
    *read_fd = fd[0];
    snprintf(path, path_size, "/dev/fd/%d", fd[0]);
    return pid;
}

TEST(io_stream_is_read_like_a_file_and_stopped_at_the_limit)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    svam_read_options ro;
    char path[64];
    int rfd, wstatus;
    pid_t pid;
    test_ctx_init(&ctx, &ta);
    /* 300 kB: several times the first 64 kB buffer, so it has to grow */
    pid = pipe_obj(300000, path, sizeof path, &rfd);
    if (!CHECK(pid > 0))
        return;
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, NULL, &m), SVAM_OK);
    close(rfd);
    CHECK(waitpid(pid, &wstatus, 0) == pid && WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0);
    if (CHECK(m.nv == 3 && m.nt == 1)) {
        CHECK(m.V[0] == 0.5 && m.V[4] == 0.25 && m.V[8] == 0.125);
        CHECK(m.T[0] == 0 && m.T[1] == 1 && m.T[2] == 2);
    }
    svam_mesh_free(&ctx, &m);
    /* the same stream with a 100 kB limit: refused, nothing returned */
    pid = pipe_obj(300000, path, sizeof path, &rfd);
    if (!CHECK(pid > 0))
        return;
    svam_read_options_init(&ro);
    ro.max_file_bytes = 100000;
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, &ro, &m), SVAM_E_LIMIT);
    CHECK_MSG(strstr(ctx.message, "more than the limit of 100000 bytes") != NULL, "'%s'",
              ctx.message);
    CHECK(m.nv == 0 && m.nt == 0 && m.V == NULL);
    close(rfd);
    waitpid(pid, &wstatus, 0);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(io_forced_format_is_parsed_as_that_format_only),
    T(io_stream_is_read_like_a_file_and_stopped_at_the_limit),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
