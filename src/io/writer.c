/* io/writer.c — all-or-nothing file writing: buffered writers into same-directory
 * temporaries, fsync, and a commit that renames every file into place or none.
 * Based on: the POSIX rename(2) atomic-replacement guarantee and the write-fsync-rename
 * idiom; earlier files are kept as hard-linked backups so a failed multi-file commit
 * can be rolled back. */
#define _XOPEN_SOURCE 700
#include "internal.h"
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#define BUF_SIZE 65536
#define MAX_NAME_TRIES 1000

struct svam_io_writer {
    svam_io_txn *txn;
    char *path;     /* the target */
    char *tmp;      /* the temporary (NULL when writing directly) */
    char *bak;      /* hard-linked backup of the earlier target during commit */
    int fd;         /* -1 once closed */
    int existed;    /* the target existed before commit (as a regular file) */
    unsigned char *buf;
    size_t len;
};

struct svam_io_txn {
    svam_ctx *ctx;
    svam_io_hooks hooks;
    svam__vec writers; /* svam_io_writer* in the order added */
    svam_status err;   /* sticky first failure */
    unsigned long counter;
};

static svam_status sys_fail(svam_ctx *ctx, int err, const char *fmt, const char *path)
{
    char text[128];
    char what[SVAM_MESSAGE_SIZE];
    svam__errno_text(err, text, sizeof text);
    snprintf(what, sizeof what, fmt, path);
    return svam__fail(ctx, SVAM_E_IO, "%s: %s", what, text);
}

static char *concat_name(svam_ctx *ctx, const char *path, const char *tag, unsigned long pid,
                         unsigned long n)
{
    size_t size = strlen(path) + strlen(tag) + 48;
    char *s = (char *)svam__malloc(ctx, size);
    if (s)
        snprintf(s, size, "%s.%s-%lu-%lu", path, tag, pid, n);
    return s;
}

svam_status svam_io_txn_begin(svam_ctx *ctx, const svam_io_hooks *hooks, svam_io_txn **out)
{
    svam_io_txn *t;
    *out = NULL;
    t = (svam_io_txn *)svam__calloc(ctx, 1, sizeof *t);
    if (!t)
        return svam__nomem(ctx, "write transaction");
    t->ctx = ctx;
    if (hooks)
        t->hooks = *hooks;
    svam__vec_init(&t->writers, sizeof(svam_io_writer *));
    *out = t;
    return SVAM_OK;
}

static void writer_free(svam_ctx *ctx, svam_io_writer *w)
{
    if (w->fd >= 0)
        close(w->fd);
    svam__free(ctx, w->path);
    svam__free(ctx, w->tmp);
    svam__free(ctx, w->bak);
    svam__free(ctx, w->buf);
    svam__free(ctx, w);
}

static svam_io_writer *writer_at(const svam_io_txn *t, size_t i)
{
    return SVAM__VEC_AT(&t->writers, svam_io_writer *, i);
}

/* Open a fresh temporary next to the target; O_EXCL makes the name ours, and the
 * 0666 mode lets the umask decide the permissions as for any new file. */
static svam_status open_temporary(svam_io_txn *t, svam_io_writer *w, const struct stat *old)
{
    int tries;
    for (tries = 0; tries < MAX_NAME_TRIES; tries++) {
        char *name = concat_name(t->ctx, w->path, "tmp", (unsigned long)getpid(), t->counter++);
        int fd;
        if (!name)
            return svam__nomem(t->ctx, "temporary file name");
        fd = open(name, O_WRONLY | O_CREAT | O_EXCL, 0666);
        if (fd >= 0) {
            if (old)
                (void)fchmod(fd, old->st_mode & 07777); /* keep the earlier file's mode */
            w->fd = fd;
            w->tmp = name;
            return SVAM_OK;
        }
        {
            int err = errno;
            svam_status s = sys_fail(t->ctx, err, "%s: cannot create a temporary file", w->path);
            svam__free(t->ctx, name);
            if (err != EEXIST)
                return s;
        }
    }
    return svam__fail(t->ctx, SVAM_E_IO, "%s: no free temporary file name", w->path);
}

svam_status svam_io_txn_add(svam_io_txn *t, const char *path, svam_io_writer **out)
{
    svam_ctx *ctx = t->ctx;
    svam_io_writer *w;
    struct stat st;
    size_t i;
    svam_status s;
    int exists;
    *out = NULL;
    if (t->err)
        return t->err;
    if (!path || !path[0])
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "empty output path");
    for (i = 0; i < t->writers.len; i++)
        if (strcmp(writer_at(t, i)->path, path) == 0)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: added twice to one transaction",
                              path);
    exists = stat(path, &st) == 0;
    if (exists && S_ISDIR(st.st_mode))
        return svam__fail(ctx, SVAM_E_IO, "%s: is a directory", path);
    w = (svam_io_writer *)svam__calloc(ctx, 1, sizeof *w);
    if (!w)
        return svam__nomem(ctx, "writer");
    w->txn = t;
    w->fd = -1;
    w->path = (char *)svam__malloc(ctx, strlen(path) + 1);
    w->buf = (unsigned char *)svam__malloc(ctx, BUF_SIZE);
    if (!w->path || !w->buf) {
        writer_free(ctx, w);
        return svam__nomem(ctx, "writer");
    }
    strcpy(w->path, path);
    if (exists && !S_ISREG(st.st_mode)) {
        /* A device or FIFO cannot be replaced by rename: write it in place. */
        w->fd = open(path, O_WRONLY);
        s = w->fd < 0 ? sys_fail(ctx, errno, "%s: cannot open for writing", path) : SVAM_OK;
    } else {
        s = open_temporary(t, w, exists ? &st : NULL);
    }
    if (!s)
        s = svam__vec_push(ctx, &t->writers, &w, 1);
    if (s) {
        if (w->tmp)
            unlink(w->tmp);
        writer_free(ctx, w);
        return s;
    }
    *out = w;
    return SVAM_OK;
}

static long do_write(svam_io_txn *t, int fd, const void *buf, size_t n)
{
    if (t->hooks.write_fn)
        return t->hooks.write_fn(t->hooks.user, fd, buf, n);
    return (long)write(fd, buf, n);
}

static int do_rename(svam_io_txn *t, const char *from, const char *to)
{
    if (t->hooks.rename_fn)
        return t->hooks.rename_fn(t->hooks.user, from, to);
    return rename(from, to);
}

static svam_status flush(svam_io_writer *w)
{
    svam_io_txn *t = w->txn;
    size_t done = 0;
    while (done < w->len) {
        long got = do_write(t, w->fd, w->buf + done, w->len - done);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0) {
            int err = got < 0 ? errno : ENOSPC;
            t->err = sys_fail(t->ctx, err, "%s: write failed", w->path);
            return t->err;
        }
        done += (size_t)got;
    }
    w->len = 0;
    return SVAM_OK;
}

svam_status svam_io_write(svam_io_writer *w, const void *data, size_t n)
{
    const unsigned char *p = (const unsigned char *)data;
    if (w->txn->err)
        return w->txn->err;
    while (n > 0) {
        size_t room = BUF_SIZE - w->len, k = n < room ? n : room;
        memcpy(w->buf + w->len, p, k);
        w->len += k;
        p += k;
        n -= k;
        if (w->len == BUF_SIZE && flush(w))
            return w->txn->err;
    }
    return SVAM_OK;
}

svam_status svam_io_puts(svam_io_writer *w, const char *s)
{
    return svam_io_write(w, s, strlen(s));
}

svam_status svam_io_printf(svam_io_writer *w, const char *fmt, ...)
{
    char small[512];
    va_list ap;
    int n;
    svam_status s;
    char *big;
    va_start(ap, fmt);
    n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0)
        return svam__fail(w->txn->ctx, SVAM_E_INVALID_ARG, "%s: bad format", w->path);
    if ((size_t)n < sizeof small)
        return svam_io_write(w, small, (size_t)n);
    big = (char *)svam__malloc(w->txn->ctx, (size_t)n + 1);
    if (!big)
        return svam__nomem(w->txn->ctx, "formatted output");
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    s = svam_io_write(w, big, (size_t)n);
    svam__free(w->txn->ctx, big);
    return s;
}

svam_status svam_io_put_double(svam_io_writer *w, double x)
{
    char buf[32];
    int n = svam__format_double(buf, x);
    return svam_io_write(w, buf, (size_t)n);
}

const char *svam_io_writer_path(const svam_io_writer *w) { return w->path; }

svam_ctx *svam__writer_ctx(const svam_io_writer *w) { return w->txn->ctx; }

static void txn_free(svam_io_txn *t)
{
    size_t i;
    for (i = 0; i < t->writers.len; i++)
        writer_free(t->ctx, writer_at(t, i));
    svam__vec_free(t->ctx, &t->writers);
    svam__free(t->ctx, t);
}

void svam_io_txn_abort(svam_io_txn *t)
{
    size_t i;
    if (!t)
        return;
    for (i = 0; i < t->writers.len; i++) {
        svam_io_writer *w = writer_at(t, i);
        if (w->fd >= 0) {
            close(w->fd);
            w->fd = -1;
        }
        if (w->tmp)
            unlink(w->tmp);
    }
    txn_free(t);
}

/* Flush, fsync and close one writer. */
static svam_status finish(svam_io_writer *w)
{
    svam_io_txn *t = w->txn;
    int fd = w->fd;
    svam_status s = flush(w);
    if (s)
        return s;
    w->fd = -1;
    if (w->tmp && fsync(fd) != 0) {
        int err = errno;
        close(fd);
        return t->err = sys_fail(t->ctx, err, "%s: fsync failed", w->path);
    }
    if (close(fd) != 0)
        return t->err = sys_fail(t->ctx, errno, "%s: close failed", w->path);
    return SVAM_OK;
}

/* Keep the earlier target reachable under a backup name until the commit is decided. */
static svam_status backup(svam_io_txn *t, svam_io_writer *w)
{
    struct stat st;
    int tries;
    w->existed = stat(w->path, &st) == 0 && S_ISREG(st.st_mode);
    if (!w->existed || t->writers.len < 2)
        return SVAM_OK;
    for (tries = 0; tries < MAX_NAME_TRIES; tries++) {
        char *name = concat_name(t->ctx, w->path, "bak", (unsigned long)getpid(), t->counter++);
        if (!name)
            return t->err = svam__nomem(t->ctx, "backup file name");
        if (link(w->path, name) == 0) {
            w->bak = name;
            return SVAM_OK;
        }
        svam__free(t->ctx, name);
        if (errno != EEXIST)
            return SVAM_OK; /* no hard links here: commit without a rollback copy */
    }
    return SVAM_OK;
}

static void fsync_directory_of(const char *path)
{
    char dir[4096];
    const char *slash = strrchr(path, '/');
    int fd;
    if (!slash) {
        strcpy(dir, ".");
    } else {
        size_t n = (size_t)(slash - path);
        if (n == 0)
            n = 1;
        if (n >= sizeof dir)
            return;
        memcpy(dir, path, n);
        dir[n] = '\0';
    }
    fd = open(dir, O_RDONLY);
    if (fd >= 0) {
        (void)fsync(fd); /* best effort: some file systems refuse fsync on directories */
        close(fd);
    }
}

/* Undo the renames of writers [0, upto): put the earlier files back (or remove files
 * that did not exist before). */
static void roll_back(svam_io_txn *t, size_t upto)
{
    size_t i;
    for (i = 0; i < upto; i++) {
        svam_io_writer *w = writer_at(t, i);
        if (!w->tmp)
            continue;
        if (w->bak) {
            /* Whether or not the earlier file could be put back, its backup must not
             * be removed afterwards: on failure it is the only copy left. */
            (void)rename(w->bak, w->path);
            svam__free(t->ctx, w->bak);
            w->bak = NULL;
        } else if (!w->existed) {
            unlink(w->path);
        }
    }
}

svam_status svam_io_txn_commit(svam_io_txn *t)
{
    size_t i, renamed = 0;
    svam_status s = t->err;
    for (i = 0; !s && i < t->writers.len; i++)
        s = finish(writer_at(t, i));
    for (i = 0; !s && i < t->writers.len; i++) {
        svam_io_writer *w = writer_at(t, i);
        if (w->tmp)
            s = backup(t, w);
    }
    for (i = 0; !s && i < t->writers.len; i++, renamed++) {
        svam_io_writer *w = writer_at(t, i);
        if (w->tmp && do_rename(t, w->tmp, w->path) != 0) {
            s = t->err = sys_fail(t->ctx, errno, "%s: cannot rename the temporary into place",
                                  w->path);
            break;
        }
    }
    if (s) {
        roll_back(t, renamed);
        for (i = renamed; i < t->writers.len; i++) {
            svam_io_writer *w = writer_at(t, i);
            if (w->tmp)
                unlink(w->tmp);
        }
    } else {
        for (i = 0; i < t->writers.len; i++)
            if (writer_at(t, i)->tmp)
                fsync_directory_of(writer_at(t, i)->path);
    }
    for (i = 0; i < t->writers.len; i++) {
        svam_io_writer *w = writer_at(t, i);
        if (w->bak)
            unlink(w->bak);
        if (w->fd >= 0) {
            close(w->fd);
            w->fd = -1;
        }
    }
    txn_free(t);
    return s;
}
