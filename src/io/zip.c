/* io/zip.c — CRC-32, measuring/writing byte sinks, and a store-only zip writer.
 * Based on: PKWARE's APPNOTE.TXT 6.3 (local file header, central directory, end of
 * central directory record; method 0 = stored) and the CRC-32 of ISO 3309 / ITU-T V.42
 * (reflected polynomial 0xEDB88320), table-driven after Sarwate (1988). */
#include "internal.h"
#include <stdarg.h>
#include <stdio.h>

void svam__crc32_table(uint32_t table[256])
{
    uint32_t i;
    for (i = 0; i < 256; i++) {
        uint32_t c = i;
        int k;
        for (k = 0; k < 8; k++)
            c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
}

uint32_t svam__crc32(const uint32_t table[256], uint32_t crc, const void *data, size_t n)
{
    const unsigned char *p = (const unsigned char *)data;
    uint32_t c = crc ^ 0xFFFFFFFFu;
    size_t i;
    for (i = 0; i < n; i++)
        c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
    return c ^ 0xFFFFFFFFu;
}

svam_status svam__sink_write(svam__sink *s, const void *data, size_t n)
{
    s->size += n;
    if (s->w)
        return svam_io_write(s->w, data, n);
    s->crc = svam__crc32(s->crc_table, s->crc, data, n);
    return SVAM_OK;
}

svam_status svam__sink_puts(svam__sink *s, const char *text)
{
    return svam__sink_write(s, text, strlen(text));
}

svam_status svam__sink_printf(svam__sink *s, const char *fmt, ...)
{
    char buf[1024];
    va_list ap;
    int n;
    va_start(ap, fmt);
    n = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= sizeof buf)
        return SVAM_E_INTERNAL; /* callers format short, bounded pieces only */
    return svam__sink_write(s, buf, (size_t)n);
}

svam_status svam__sink_double(svam__sink *s, double x)
{
    char buf[32];
    int n = svam__format_double(buf, x);
    return svam__sink_write(s, buf, (size_t)n);
}

svam_status svam__sink_xml_text(svam__sink *s, const char *text)
{
    svam_status st = SVAM_OK;
    const char *run = text;
    for (; *text && !st; text++) {
        const char *esc = NULL;
        switch (*text) {
        case '&': esc = "&amp;"; break;
        case '<': esc = "&lt;"; break;
        case '>': esc = "&gt;"; break;
        case '"': esc = "&quot;"; break;
        case '\'': esc = "&apos;"; break;
        default: break;
        }
        if (esc) {
            st = svam__sink_write(s, run, (size_t)(text - run));
            if (!st)
                st = svam__sink_puts(s, esc);
            run = text + 1;
        }
    }
    return st ? st : svam__sink_write(s, run, (size_t)(text - run));
}

/* ---- zip -------------------------------------------------------------------------------- */

typedef struct svam__zip_entry {
    char name[64];
    uint32_t crc;
    uint32_t size;
    uint32_t offset;
} svam__zip_entry;

/* MS-DOS date of 1980-01-01, time 00:00: fixed, so archives are byte-reproducible. */
#define DOS_DATE 0x0021u
#define DOS_TIME 0x0000u

static void le16(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v & 0xff);
    p[1] = (unsigned char)(v >> 8 & 0xff);
}

static void le32(unsigned char *p, uint32_t v)
{
    le16(p, v & 0xffff);
    le16(p + 2, v >> 16);
}

void svam__zip_init(svam__zip *z, svam_io_writer *w)
{
    memset(z, 0, sizeof *z);
    z->w = w;
    z->ctx = svam__writer_ctx(w);
    svam__crc32_table(z->crc_table);
    svam__vec_init(&z->entries, sizeof(svam__zip_entry));
}

static svam_status zip_write(svam__zip *z, const void *data, size_t n)
{
    z->offset += n;
    return svam_io_write(z->w, data, n);
}

static svam_status too_big(svam__zip *z, const char *name)
{
    return svam__fail(z->ctx, SVAM_E_LIMIT,
                      "%s: zip entry %s exceeds 4 GiB (zip64 is not written)",
                      svam_io_writer_path(z->w), name);
}

/* Local header (30 bytes) + name; stored, no extra field. */
static svam_status local_header(svam__zip *z, const svam__zip_entry *e)
{
    unsigned char h[30];
    size_t nl = strlen(e->name);
    le32(h, 0x04034b50u);
    le16(h + 4, 20);        /* version needed: 2.0 */
    le16(h + 6, 0);         /* flags */
    le16(h + 8, 0);         /* method: stored */
    le16(h + 10, DOS_TIME);
    le16(h + 12, DOS_DATE);
    le32(h + 14, e->crc);
    le32(h + 18, e->size);  /* compressed = uncompressed */
    le32(h + 22, e->size);
    le16(h + 26, (uint32_t)nl);
    le16(h + 28, 0);
    {
        svam_status s = zip_write(z, h, sizeof h);
        return s ? s : zip_write(z, e->name, nl);
    }
}

svam_status svam__zip_add(svam__zip *z, const char *name, svam__produce_fn produce, void *user)
{
    svam__zip_entry e;
    svam__sink m;
    svam_status s;
    memset(&e, 0, sizeof e);
    if (strlen(name) >= sizeof e.name)
        return svam__fail(z->ctx, SVAM_E_INTERNAL, "zip entry name too long: %s", name);
    strcpy(e.name, name);
    memset(&m, 0, sizeof m);
    m.crc_table = z->crc_table;
    if ((s = produce(user, &m)))
        return s;
    if (m.size > 0xFFFFFFFFu || z->offset > 0xFFFFFFFFu)
        return too_big(z, name);
    e.crc = m.crc;
    e.size = (uint32_t)m.size;
    e.offset = (uint32_t)z->offset;
    if ((s = svam__vec_push(z->ctx, &z->entries, &e, 1)) || (s = local_header(z, &e)))
        return s;
    memset(&m, 0, sizeof m);
    m.w = z->w;
    m.crc_table = z->crc_table;
    if ((s = produce(user, &m)))
        return s;
    if (m.size != e.size)
        return svam__fail(z->ctx, SVAM_E_INTERNAL, "zip entry %s changed size between passes",
                          name);
    z->offset += m.size;
    return SVAM_OK;
}

svam_status svam__zip_finish(svam__zip *z)
{
    const svam__zip_entry *e = (const svam__zip_entry *)z->entries.data;
    uint64_t start = z->offset;
    unsigned char h[46], end[22];
    size_t i;
    svam_status s;
    for (i = 0; i < z->entries.len; i++) {
        size_t nl = strlen(e[i].name);
        le32(h, 0x02014b50u);
        le16(h + 4, 20);     /* made by: MS-DOS-compatible attributes, version 2.0 */
        le16(h + 6, 20);     /* needed */
        le16(h + 8, 0);
        le16(h + 10, 0);
        le16(h + 12, DOS_TIME);
        le16(h + 14, DOS_DATE);
        le32(h + 16, e[i].crc);
        le32(h + 20, e[i].size);
        le32(h + 24, e[i].size);
        le16(h + 28, (uint32_t)nl);
        le16(h + 30, 0);     /* extra */
        le16(h + 32, 0);     /* comment */
        le16(h + 34, 0);     /* disk */
        le16(h + 36, 0);     /* internal attributes */
        le32(h + 38, 0);     /* external attributes */
        le32(h + 42, e[i].offset);
        if ((s = zip_write(z, h, sizeof h)) || (s = zip_write(z, e[i].name, nl)))
            return s;
    }
    if (z->offset > 0xFFFFFFFFu || z->entries.len > 0xFFFF)
        return too_big(z, "(central directory)");
    le32(end, 0x06054b50u);
    le16(end + 4, 0);
    le16(end + 6, 0);
    le16(end + 8, (uint32_t)z->entries.len);
    le16(end + 10, (uint32_t)z->entries.len);
    le32(end + 12, (uint32_t)(z->offset - start));
    le32(end + 16, (uint32_t)start);
    le16(end + 20, 0);
    return zip_write(z, end, sizeof end);
}

void svam__zip_free(svam__zip *z) { svam__vec_free(z->ctx, &z->entries); }
