/* io/read.c — reading a mesh file: limits, loading the bytes, telling the formats apart.
 * Based on: the STL format (3D Systems, 1989: binary = 80-byte header, uint32 count,
 * 50 bytes per facet) and the Wavefront OBJ format (Wavefront Technologies, 1990s). */
#define _XOPEN_SOURCE 700
#include "internal.h"
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

/* Default file-size limit: room for a 50M-triangle ASCII STL and more. */
#if SIZE_MAX > 0xffffffffu
#define DEFAULT_MAX_FILE_BYTES ((size_t)8 << 30)
#else
#define DEFAULT_MAX_FILE_BYTES (SIZE_MAX / 2)
#endif

void svam_read_options_init(svam_read_options *o)
{
    memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
}

svam_status svam__read_limits_resolve(svam_ctx *ctx, const svam_read_options *opt,
                                      svam__read_limits *out)
{
    size_t maxv;
    memset(out, 0, sizeof *out);
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_read_options"))
        return SVAM_E_INVALID_ARG;
    if (opt) {
        out->max_triangles = opt->max_triangles;
        out->max_file_bytes = opt->max_file_bytes;
        out->max_vertices = opt->max_vertices;
        out->format = opt->format;
    }
    if (!out->max_triangles)
        out->max_triangles = SVAM_IO_DEFAULT_MAX_TRIANGLES;
    if (!out->max_file_bytes)
        out->max_file_bytes = DEFAULT_MAX_FILE_BYTES;
    /* Triangle corners are uint32 indices. */
    if (out->max_triangles > UINT32_MAX / 3)
        out->max_triangles = UINT32_MAX / 3;
    maxv = out->max_triangles * 3;
    if (!out->max_vertices)
        out->max_vertices = maxv;
    if (out->max_vertices > UINT32_MAX)
        out->max_vertices = UINT32_MAX;
    return SVAM_OK;
}

void *svam__shrink(svam_ctx *ctx, svam__vec *v)
{
    void *p = v->len ? svam__realloc_array(ctx, v->data, v->len, v->elem) : NULL;
    if (!p)
        p = v->data; /* keep the larger block: shrinking is only an economy */
    v->data = p;
    return svam__vec_release(v);
}

svam_status svam__mesh_from_soup(svam_ctx *ctx, double *V, size_t nt, svam_mesh *out)
{
    size_t i;
    uint32_t *T = (uint32_t *)svam__malloc_array(ctx, nt * 3, sizeof *T);
    if (!T) {
        svam__free(ctx, V);
        return svam__nomem(ctx, "triangle indices");
    }
    for (i = 0; i < nt * 3; i++)
        T[i] = (uint32_t)i;
    out->V = V;
    out->T = T;
    out->nv = nt * 3;
    out->nt = nt;
    return SVAM_OK;
}

static int has_nul(const unsigned char *d, size_t n) { return memchr(d, 0, n) != NULL; }

static size_t skip_space(const unsigned char *d, size_t n, size_t i)
{
    while (i < n && (d[i] == ' ' || d[i] == '\t' || d[i] == '\r' || d[i] == '\n' ||
                     d[i] == '\f' || d[i] == '\v'))
        i++;
    return i;
}

static int starts_with_solid(const unsigned char *d, size_t n)
{
    size_t i = skip_space(d, n, 0);
    return n - i >= 5 && svam__token_is((const char *)d + i, 5, "solid") &&
           (n - i == 5 || d[i + 5] == ' ' || d[i + 5] == '\t' || d[i + 5] == '\r' ||
            d[i + 5] == '\n');
}

/* Does the text start (after comments and blanks) with a known OBJ statement? */
static int looks_like_obj(const unsigned char *d, size_t n)
{
    static const char *const kw[] = {"v", "vt", "vn", "f", "o", "g", "s", "usemtl", "mtllib"};
    size_t i = 0, k, len;
    for (;;) {
        i = skip_space(d, n, i);
        if (i < n && d[i] == '#') {
            while (i < n && d[i] != '\n')
                i++;
            continue;
        }
        break;
    }
    for (len = 0; i + len < n && d[i + len] > ' ' && d[i + len] < 0x7f; len++)
        ;
    for (k = 0; k < sizeof kw / sizeof kw[0]; k++)
        if (svam__token_is((const char *)d + i, len, kw[k]))
            return 1;
    return 0;
}

/* Text, judging by the first KiB: printable ASCII, UTF-8 bytes and whitespace only. */
static int looks_like_text(const unsigned char *d, size_t n)
{
    size_t i;
    if (n > 1024)
        n = 1024;
    for (i = 0; i < n; i++)
        if (d[i] < 0x20 && d[i] != '\t' && d[i] != '\n' && d[i] != '\r' && d[i] != '\f' &&
            d[i] != '\v')
            return 0;
    return 1;
}

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* The binary STL size mismatch explained: truncated, trailing bytes, or a count that
 * cannot be a binary STL at all. */
static svam_status stl_size_error(svam_ctx *ctx, const char *name, const unsigned char *d,
                                  size_t size)
{
    uint64_t count, want;
    if (size < 84)
        return svam__fail(ctx, SVAM_E_PARSE,
                          "%s: truncated binary STL: %zu bytes, shorter than the 84-byte header",
                          name, size);
    count = le32(d + 80);
    want = 84 + 50 * count;
    if (want > size)
        return svam__fail(ctx, SVAM_E_PARSE,
                          "%s: truncated binary STL: header says %llu triangles (%llu bytes), "
                          "file has %zu bytes (triangle %llu is incomplete)",
                          name, (unsigned long long)count, (unsigned long long)want, size,
                          (unsigned long long)((size - 84) / 50));
    return svam__fail(ctx, SVAM_E_PARSE,
                      "%s: binary STL size mismatch: header says %llu triangles (%llu bytes), "
                      "file has %zu bytes (%llu trailing bytes)",
                      name, (unsigned long long)count, (unsigned long long)want, size,
                      (unsigned long long)(size - want));
}

static int binary_size_matches(const unsigned char *d, size_t size)
{
    return size >= 84 && (uint64_t)size == 84 + 50 * (uint64_t)le32(d + 80);
}

static svam_status read_stl_auto(svam_ctx *ctx, const unsigned char *d, size_t size,
                                 const char *name, const svam__read_limits *lim, svam_mesh *out)
{
    if (binary_size_matches(d, size))
        return svam__read_stl_binary(ctx, d, size, name, lim, out);
    if (starts_with_solid(d, size) && !has_nul(d, size))
        return svam__read_stl_ascii(ctx, (const char *)d, size, name, lim, out);
    if (!has_nul(d, size) && looks_like_text(d, size)) {
        char shown[40];
        size_t i = skip_space(d, size, 0), len = 0;
        while (i + len < size && d[i + len] > ' ')
            len++;
        svam__token_show((const char *)d + i, len, shown);
        return svam__fail(ctx, SVAM_E_PARSE,
                          "%s: not an STL file: text that does not start with 'solid' "
                          "(found '%s')",
                          name, shown);
    }
    if (starts_with_solid(d, size) || has_nul(d, size) || size >= 84)
        return stl_size_error(ctx, name, d, size);
    return svam__fail(ctx, SVAM_E_PARSE,
                      "%s: not an STL file: too short for binary STL (%zu bytes) and no "
                      "'solid' keyword",
                      name, size);
}

static svam_status read_memory(svam_ctx *ctx, const unsigned char *d, size_t size,
                               const char *name, svam_mesh_format fmt,
                               const svam__read_limits *lim, svam_mesh *out);

svam_status svam_io_read_mesh_memory(svam_ctx *ctx, const void *data, size_t size,
                                     const char *name, svam_mesh_format fmt,
                                     const svam_read_options *opt, svam_mesh *out)
{
    svam__read_limits lim;
    svam_status s;
    memset(out, 0, sizeof *out);
    if (!name)
        name = "<memory>";
    if (svam__read_limits_resolve(ctx, opt, &lim))
        return SVAM_E_INVALID_ARG;
    if (fmt == SVAM_FORMAT_AUTO)
        fmt = lim.format;
    if (!data && size)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: NULL data", name);
    s = read_memory(ctx, (const unsigned char *)data, size, name, fmt, &lim, out);
    if (s == SVAM_E_NOMEM)
        svam__prefix(ctx, s, "%s", name); /* the parsers' NOMEM messages name no file */
    return s;
}

static svam_status read_memory(svam_ctx *ctx, const unsigned char *d, size_t size,
                               const char *name, svam_mesh_format fmt,
                               const svam__read_limits *lim, svam_mesh *out)
{
    if (size > lim->max_file_bytes)
        return svam__fail(ctx, SVAM_E_LIMIT, "%s: %zu bytes exceeds the limit of %zu bytes",
                          name, size, lim->max_file_bytes);
    if (size == 0)
        return svam__fail(ctx, SVAM_E_PARSE, "%s: empty file (0 bytes)", name);
    switch (fmt) {
    case SVAM_FORMAT_STL_BINARY:
        if (!binary_size_matches(d, size))
            return stl_size_error(ctx, name, d, size);
        return svam__read_stl_binary(ctx, d, size, name, lim, out);
    case SVAM_FORMAT_STL_ASCII:
        if (has_nul(d, size))
            return svam__fail(ctx, SVAM_E_PARSE, "%s: not an ASCII STL: contains NUL bytes",
                              name);
        return svam__read_stl_ascii(ctx, (const char *)d, size, name, lim, out);
    case SVAM_FORMAT_OBJ:
        return svam__read_obj(ctx, (const char *)d, size, name, lim, out);
    case SVAM_FORMAT_VRML:
        return svam__read_vrml(ctx, (const char *)d, size, name, lim, out);
    case SVAM_FORMAT_3MF:
        return svam__fail(ctx, SVAM_E_UNSUPPORTED,
                          "%s: reading 3MF is not supported (export STL or OBJ)", name);
    case SVAM_FORMAT_AUTO:
        break;
    default:
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: unknown mesh format %d", name, (int)fmt);
    }
    if (!binary_size_matches(d, size) && size >= 4 && memcmp(d, "PK\3\4", 4) == 0)
        return svam__fail(ctx, SVAM_E_UNSUPPORTED,
                          "%s: a zip archive (3MF?): reading it is not supported (export STL "
                          "or OBJ)",
                          name);
    if (svam__has_extension(name, ".obj"))
        return svam__read_obj(ctx, (const char *)d, size, name, lim, out);
    if (svam__has_extension(name, ".wrl") || (size >= 5 && memcmp(d, "#VRML", 5) == 0))
        return svam__read_vrml(ctx, (const char *)d, size, name, lim, out);
    if (svam__has_extension(name, ".stl") || binary_size_matches(d, size) ||
        starts_with_solid(d, size))
        return read_stl_auto(ctx, d, size, name, lim, out);
    if (!has_nul(d, size) && looks_like_obj(d, size))
        return svam__read_obj(ctx, (const char *)d, size, name, lim, out);
    return svam__fail(ctx, SVAM_E_PARSE,
                      "%s: not a mesh file: neither STL (binary size or 'solid') nor OBJ", name);
}

static svam_status io_error(svam_ctx *ctx, const char *what, const char *path, int err)
{
    char text[128];
    svam__errno_text(err, text, sizeof text);
    return svam__fail(ctx, SVAM_E_IO, "%s: cannot %s: %s", path, what, text);
}

/* Read the whole of fd (regular file of known size, or a stream) into a buffer. */
static svam_status slurp(svam_ctx *ctx, int fd, const char *path, const struct stat *st,
                         size_t limit, unsigned char **out, size_t *out_size)
{
    size_t cap, len = 0;
    unsigned char *buf;
    if (S_ISREG(st->st_mode)) {
        if ((uint64_t)st->st_size > (uint64_t)limit)
            return svam__fail(ctx, SVAM_E_LIMIT, "%s: %llu bytes exceeds the limit of %zu bytes",
                              path, (unsigned long long)st->st_size, limit);
        cap = (size_t)st->st_size + 1; /* +1 sees a file that grew while we read */
    } else {
        cap = 65536;
    }
    buf = (unsigned char *)svam__malloc(ctx, cap);
    if (!buf)
        return svam__nomem(ctx, "file contents");
    for (;;) {
        ssize_t got;
        if (len == cap) {
            unsigned char *nb;
            if (len > limit) {
                svam__free(ctx, buf);
                return svam__fail(ctx, SVAM_E_LIMIT, "%s: more than the limit of %zu bytes",
                                  path, limit);
            }
            nb = (unsigned char *)svam__realloc_array(ctx, buf, cap * 2, 1);
            if (!nb) {
                svam__free(ctx, buf);
                return svam__nomem(ctx, "file contents");
            }
            buf = nb;
            cap *= 2;
        }
        got = read(fd, buf + len, cap - len);
        if (got < 0 && errno == EINTR)
            continue;
        if (got < 0) {
            int err = errno;
            svam__free(ctx, buf);
            return io_error(ctx, "read", path, err);
        }
        if (got == 0)
            break;
        len += (size_t)got;
    }
    if (len > limit) {
        svam__free(ctx, buf);
        return svam__fail(ctx, SVAM_E_LIMIT, "%s: more than the limit of %zu bytes", path, limit);
    }
    *out = buf;
    *out_size = len;
    return SVAM_OK;
}

svam_status svam_io_read_mesh(svam_ctx *ctx, const char *path, const svam_read_options *opt,
                              svam_mesh *out)
{
    svam__read_limits lim;
    struct stat st;
    unsigned char *buf = NULL;
    size_t size = 0;
    svam_status s;
    int fd;
    memset(out, 0, sizeof *out);
    if (!path)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "NULL path");
    if (svam__read_limits_resolve(ctx, opt, &lim))
        return SVAM_E_INVALID_ARG;
    fd = open(path, O_RDONLY);
    if (fd < 0)
        return io_error(ctx, "open", path, errno);
    if (fstat(fd, &st) != 0) {
        int err = errno;
        close(fd);
        return io_error(ctx, "stat", path, err);
    }
    if (S_ISDIR(st.st_mode)) {
        close(fd);
        return svam__fail(ctx, SVAM_E_IO, "%s: is a directory, not a mesh file", path);
    }
    s = slurp(ctx, fd, path, &st, lim.max_file_bytes, &buf, &size);
    close(fd);
    if (s == SVAM_E_NOMEM)
        return svam__prefix(ctx, s, "%s", path);
    if (s)
        return s;
    s = svam_io_read_mesh_memory(ctx, buf, size, path, SVAM_FORMAT_AUTO, opt, out);
    svam__free(ctx, buf);
    return s;
}
