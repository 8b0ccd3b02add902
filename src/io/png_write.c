/* io/png_write.c — PNG writer for 8-bit RGB images, uncompressed (stored deflate blocks).
 * Based on: PNG Specification, 2nd ed. (W3C / ISO 15948: signature, IHDR/IDAT/IEND
 * chunks, CRC-32, filter type 0), RFC 1950 (zlib stream, Adler-32) and RFC 1951 §3.2.4
 * (non-compressed deflate blocks of at most 65535 bytes). */
#include "internal.h"
#include <stdint.h>

#define BLOCK 65535u

typedef struct png_out {
    svam_io_writer *w;
    uint32_t crc_table[256];
} png_out;

static void be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24);
    p[1] = (unsigned char)(v >> 16 & 0xff);
    p[2] = (unsigned char)(v >> 8 & 0xff);
    p[3] = (unsigned char)(v & 0xff);
}

/* One chunk: length, type, data, CRC over type and data. */
static svam_status chunk(png_out *o, const char type[4], const unsigned char *data, size_t n)
{
    unsigned char head[8], tail[4];
    uint32_t crc;
    svam_status s;
    be32(head, (uint32_t)n);
    memcpy(head + 4, type, 4);
    crc = svam__crc32(o->crc_table, 0, head + 4, 4);
    crc = svam__crc32(o->crc_table, crc, data, n);
    be32(tail, crc);
    if ((s = svam_io_write(o->w, head, 8)) || (s = svam_io_write(o->w, data, n)))
        return s;
    return svam_io_write(o->w, tail, 4);
}

/* Byte k of the filtered image stream: each row is a 0 (no filter) then its pixels. */
typedef struct raw_stream {
    const uint8_t *rgb;
    size_t row_bytes; /* 3 × width */
    size_t pos;       /* position in the stream */
} raw_stream;

static size_t raw_take(raw_stream *r, unsigned char *out, size_t n)
{
    size_t done = 0, stride = r->row_bytes + 1;
    while (done < n) {
        size_t row = r->pos / stride, col = r->pos % stride, k;
        if (col == 0) {
            out[done++] = 0;
            r->pos++;
            continue;
        }
        k = stride - col;
        if (k > n - done)
            k = n - done;
        memcpy(out + done, r->rgb + row * r->row_bytes + (col - 1), k);
        done += k;
        r->pos += k;
    }
    return done;
}

static uint32_t adler32(uint32_t a, const unsigned char *p, size_t n)
{
    uint32_t s1 = a & 0xffff, s2 = a >> 16;
    size_t i;
    for (i = 0; i < n; i++) {
        s1 = (s1 + p[i]) % 65521u;
        s2 = (s2 + s1) % 65521u;
    }
    return s2 << 16 | s1;
}

/* The zlib stream, one IDAT chunk per stored block. */
static svam_status idat(png_out *o, svam_ctx *ctx, raw_stream *r, uint64_t total)
{
    unsigned char *buf = (unsigned char *)svam__malloc(ctx, BLOCK + 16);
    uint32_t adler = 1;
    uint64_t left = total;
    svam_status s = SVAM_OK;
    int first = 1;
    if (!buf)
        return svam__nomem(ctx, "PNG block");
    while (!s) {
        size_t k = 0, n = left > BLOCK ? BLOCK : (size_t)left, got;
        int last = left <= BLOCK;
        if (first) {
            buf[k++] = 0x78; /* deflate, 32K window */
            buf[k++] = 0x01; /* no dictionary, fastest; (0x7801 % 31 == 0) */
        }
        buf[k++] = (unsigned char)(last ? 1 : 0); /* BFINAL, BTYPE = 00 */
        buf[k++] = (unsigned char)(n & 0xff);
        buf[k++] = (unsigned char)(n >> 8);
        buf[k++] = (unsigned char)(~n & 0xff);
        buf[k++] = (unsigned char)(~n >> 8 & 0xff);
        got = raw_take(r, buf + k, n);
        adler = adler32(adler, buf + k, got);
        k += got;
        left -= got;
        if (last) {
            be32(buf + k, adler);
            k += 4;
        }
        s = chunk(o, "IDAT", buf, k);
        first = 0;
        if (last)
            break;
    }
    svam__free(ctx, buf);
    return s;
}

svam_status svam_io_write_png_to(svam_io_writer *w, uint32_t width, uint32_t height,
                                 const uint8_t *rgb)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    svam_ctx *ctx = svam__writer_ctx(w);
    unsigned char ihdr[13];
    png_out o;
    raw_stream r;
    svam_status s;
    if (width == 0 || height == 0 || width > 0x7fffffffu || height > 0x7fffffffu || !rgb)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: bad PNG size %lux%lu",
                          svam_io_writer_path(w), (unsigned long)width, (unsigned long)height);
    if ((uint64_t)width * 3 + 1 > (uint64_t)SIZE_MAX / height)
        return svam__fail(ctx, SVAM_E_LIMIT, "%s: image too large", svam_io_writer_path(w));
    o.w = w;
    svam__crc32_table(o.crc_table);
    be32(ihdr, width);
    be32(ihdr + 4, height);
    ihdr[8] = 8;  /* bit depth */
    ihdr[9] = 2;  /* colour type: truecolour RGB */
    ihdr[10] = 0; /* deflate */
    ihdr[11] = 0; /* adaptive filtering (we use filter 0 on every row) */
    ihdr[12] = 0; /* no interlace */
    r.rgb = rgb;
    r.row_bytes = (size_t)width * 3;
    r.pos = 0;
    if ((s = svam_io_write(w, sig, sizeof sig)) || (s = chunk(&o, "IHDR", ihdr, sizeof ihdr)) ||
        (s = idat(&o, ctx, &r, ((uint64_t)width * 3 + 1) * height)))
        return s;
    return chunk(&o, "IEND", NULL, 0);
}

svam_status svam_io_write_png(svam_ctx *ctx, const char *path, uint32_t width, uint32_t height,
                              const uint8_t *rgb)
{
    svam_io_txn *t;
    svam_io_writer *w;
    svam_status s;
    if (width == 0 || height == 0 || !rgb)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: bad PNG size %lux%lu",
                          path ? path : "(null)", (unsigned long)width, (unsigned long)height);
    if ((s = svam_io_txn_begin(ctx, NULL, &t)))
        return s;
    if ((s = svam_io_txn_add(t, path, &w)) || (s = svam_io_write_png_to(w, width, height, rgb))) {
        svam_io_txn_abort(t);
        return s;
    }
    return svam_io_txn_commit(t);
}
