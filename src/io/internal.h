/* io/internal.h — helpers shared by the io module's readers and writers (not installed). */
#ifndef SVAM_IO_INTERNAL_H
#define SVAM_IO_INTERNAL_H

#include "core/internal.h"
#include "svam/io.h"

/* Readers report progress ("read", fraction of the input) and honour cancellation
 * every 2^16 triangles or lines. */
#define SVAM__PROGRESS_EVERY 0xffffu

/* Resolved read limits (defaults filled in). */
typedef struct svam__read_limits {
    size_t max_triangles;
    size_t max_file_bytes;
    size_t max_vertices;
    svam_mesh_format format;
} svam__read_limits;

/* opt's limits with the defaults filled in; SVAM_E_INVALID_ARG for a struct_size other
 * than this library's (common.h). */
svam_status svam__read_limits_resolve(svam_ctx *ctx, const svam_read_options *opt,
                                      svam__read_limits *out);

/* A cursor over text in memory. Lines are counted from 1. */
typedef struct svam__text {
    const char *p;
    const char *end;
    unsigned long line;
    const char *name;      /* file name for messages */
    char dp[8];            /* the C locale's decimal point, for strtod */
} svam__text;

void svam__text_init(svam__text *s, const void *data, size_t size, const char *name);

/* Number parsing results. */
enum {
    SVAM__NUM_OK = 0,
    SVAM__NUM_SYNTAX = 1,      /* not a decimal number */
    SVAM__NUM_NONFINITE = 2,   /* "nan", "inf", or a value beyond double range */
    SVAM__NUM_TOO_LONG = 3     /* more characters than any sensible number */
};

/* Parse the token [tok, tok+len) as a decimal double, independently of the locale.
 * out == NULL only checks the grammar (a value beyond double range then passes). */
int svam__parse_double(const svam__text *s, const char *tok, size_t len, double *out);
/* True if the token spells NaN or infinity (any case, optional sign, "nan(...)"). */
int svam__is_nonfinite_word(const char *tok, size_t len);
/* Case-insensitive comparison of a token with a lower-case keyword. */
int svam__token_is(const char *tok, size_t len, const char *kw);
/* Quote a token for a message: at most ~24 characters, non-printables as '?'. */
void svam__token_show(const char *tok, size_t len, char out[40]);

/* The parsers: data is the whole file; they fill *out only on success. */
svam_status svam__read_stl_binary(svam_ctx *ctx, const unsigned char *data, size_t size,
                                  const char *name, const svam__read_limits *lim,
                                  svam_mesh *out);
svam_status svam__read_stl_ascii(svam_ctx *ctx, const char *data, size_t size,
                                 const char *name, const svam__read_limits *lim, svam_mesh *out);
svam_status svam__read_obj(svam_ctx *ctx, const char *data, size_t size, const char *name,
                           const svam__read_limits *lim, svam_mesh *out);
svam_status svam__read_vrml(svam_ctx *ctx, const char *data, size_t size, const char *name,
                            const svam__read_limits *lim, svam_mesh *out);

/* VRML geometry (vrml_geom.c). Affine maps are row-major 3×4 doubles. */
typedef struct svam__vrml_transform {
    double translation[3], rotation[4], scale[3], scale_orientation[4], center[3];
} svam__vrml_transform;
void svam__vrml_affine_identity(double m[12]);
/* out = a · b (out may alias a or b). */
void svam__vrml_affine_mul(const double a[12], const double b[12], double out[12]);
/* Rotation by r[3] radians about the axis r[0..2] (not zero). */
void svam__vrml_affine_rotation(const double r[4], double m[12]);
void svam__vrml_affine_translation(double x, double y, double z, double m[12]);
double svam__vrml_affine_det(const double m[12]);
/* The Transform node's map to its parent. */
void svam__vrml_transform_matrix(const svam__vrml_transform *f, double m[12]);
/* out = m · p (p, out: 3 doubles). */
void svam__vrml_apply(const double m[12], const double *p, double *out);
/* May polygon q (k corners, indices into pts: 3 doubles each) be fan-split from q[0]? */
int svam__vrml_polygon_is_convex(const double *pts, const int32_t *q, size_t k);

/* Release v's buffer shrunk to its length (the unshrunk one if realloc fails). */
void *svam__shrink(svam_ctx *ctx, svam__vec *v);

/* Turn n unwelded triangles (V of 9n doubles, owned) into a mesh with T = 0..3n-1. */
svam_status svam__mesh_from_soup(svam_ctx *ctx, double *V, size_t nt, svam_mesh *out);

/* "%.17g" with '.' as decimal point; returns the length. buf must hold 32 chars. */
int svam__format_double(char *buf, double x);

/* Case-insensitive check of a path's extension (ext given with the dot, lower case). */
int svam__has_extension(const char *path, const char *ext);

/* Check a mesh before writing it: finite coordinates, corners (3 or 4 per cell) < nv,
 * counts within 32 bits. Messages name path and the cell kind ("triangle", "tet"). */
svam_status svam__check_cells(svam_ctx *ctx, const char *path, const double *V, size_t nv,
                              const uint32_t *C, size_t nc, int corners, const char *cell);

/* The context a writer's transaction reports through. */
svam_ctx *svam__writer_ctx(const svam_io_writer *w);

/* POSIX error text, thread-safe. */
void svam__errno_text(int err, char *buf, size_t size);

/* ---- CRC-32 (ISO 3309 / zip / PNG polynomial 0xEDB88320, reflected) ------------------ */

/* Fill the 256-entry table (per call: no static mutable state). */
void svam__crc32_table(uint32_t table[256]);
/* CRC of the data following data whose CRC was crc (start with 0), like zlib's crc32. */
uint32_t svam__crc32(const uint32_t table[256], uint32_t crc, const void *data, size_t n);

/* ---- byte sinks: the same producer run once to measure (CRC, size) and once to write -- */

typedef struct svam__sink {
    svam_io_writer *w;            /* NULL: only measure */
    const uint32_t *crc_table;
    uint32_t crc;
    uint64_t size;
} svam__sink;

svam_status svam__sink_write(svam__sink *s, const void *data, size_t n);
svam_status svam__sink_puts(svam__sink *s, const char *text);
svam_status svam__sink_printf(svam__sink *s, const char *fmt, ...) SVAM__PRINTF(2, 3);
svam_status svam__sink_double(svam__sink *s, double x);
/* text with XML's five special characters escaped. */
svam_status svam__sink_xml_text(svam__sink *s, const char *text);

typedef svam_status (*svam__produce_fn)(void *user, svam__sink *s);

/* ---- store-only zip archive (PKWARE APPNOTE 6.3: local headers, central directory) -- */

typedef struct svam__zip {
    svam_io_writer *w;
    svam_ctx *ctx;
    uint32_t crc_table[256];
    svam__vec entries;   /* svam__zip_entry */
    uint64_t offset;     /* bytes written so far */
} svam__zip;

void svam__zip_init(svam__zip *z, svam_io_writer *w);
/* Add one stored entry whose bytes produce() emits (called twice: measure, then write;
 * it must emit the same bytes both times). */
svam_status svam__zip_add(svam__zip *z, const char *name, svam__produce_fn produce, void *user);
/* Write the central directory. */
svam_status svam__zip_finish(svam__zip *z);
void svam__zip_free(svam__zip *z);

#endif
