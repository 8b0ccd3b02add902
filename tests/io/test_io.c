/* tests/io/test_io.c — mesh readers against hostile files, exact round trips of every
 * writer, allocation-failure injection, and all-or-nothing writing. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "svam/io.h"
#include "io/internal.h"
#include <dirent.h>
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- helpers --------------------------------------------------------------------------- */

static char *path_in(char *buf, size_t size, const char *dir, const char *name)
{
    if (snprintf(buf, size, "%s/%s", dir, name) >= (int)size)
        buf[0] = '\0';
    return buf;
}

/* Whole file into a malloc'd buffer (test side, plain malloc). NULL if unreadable. */
static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t cap = 0;
    *n = 0;
    if (!f)
        return NULL;
    for (;;) {
        size_t got;
        if (*n == cap) {
            unsigned char *nb = (unsigned char *)realloc(buf, cap ? 2 * cap : 4096);
            if (!nb)
                break;
            buf = nb;
            cap = cap ? 2 * cap : 4096;
        }
        got = fread(buf + *n, 1, cap - *n, f);
        if (got == 0)
            break;
        *n += got;
    }
    fclose(f);
    return buf;
}

static int same_file_bytes(const char *a, const char *b)
{
    size_t na, nb;
    unsigned char *da = slurp(a, &na), *db = slurp(b, &nb);
    int same = da && db && na == nb && memcmp(da, db, na) == 0;
    free(da);
    free(db);
    return same;
}

/* Entries of dir whose name contains ".tmp-" or ".bak-" (leftovers of the writer). */
static int leftovers(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d)
        return -1;
    while ((e = readdir(d)) != NULL)
        if (strstr(e->d_name, ".tmp-") || strstr(e->d_name, ".bak-"))
            n++;
    closedir(d);
    return n;
}

/* The test's scratch directory, emptied of the files an earlier run left. */
static const char *fresh_tmpdir(void)
{
    const char *dir = test_tmpdir();
    DIR *d = opendir(dir);
    struct dirent *e;
    char path[4096];
    while (d && (e = readdir(d)) != NULL)
        if (e->d_name[0] != '.')
            unlink(path_in(path, sizeof path, dir, e->d_name));
    if (d)
        closedir(d);
    return dir;
}

static int mesh_is_zeroed(const svam_mesh *m)
{
    return m->V == NULL && m->T == NULL && m->nv == 0 && m->nt == 0;
}

static int same_double(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }

/* Deterministic pseudo-random numbers (no time seeds). */
static uint64_t rng_next(uint64_t *s)
{
    *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
    return *s >> 11;
}

static double rng_double(uint64_t *s)
{
    /* A spread of magnitudes and full 53-bit mantissas. */
    double m = (double)rng_next(s) / 9007199254740992.0 - 0.5;
    int e = (int)(rng_next(s) % 40) - 20;
    return ldexp(m, e);
}

/* An octahedron: 6 vertices, 8 triangles, outward. */
static const double octa_V[] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
static const uint32_t octa_T[] = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4,
                                  2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};

static svam_mesh octahedron(void)
{
    svam_mesh m;
    m.V = (double *)octa_V;
    m.T = (uint32_t *)octa_T;
    m.nv = 6;
    m.nt = 8;
    return m;
}

/* A random mesh with n vertices and t triangles; arrays malloc'd (free with free()). */
static svam_mesh random_mesh(size_t nv, size_t nt, int floats, uint64_t seed)
{
    svam_mesh m;
    size_t i;
    m.nv = nv;
    m.nt = nt;
    m.V = (double *)malloc(nv * 3 * sizeof(double));
    m.T = (uint32_t *)malloc(nt * 3 * sizeof(uint32_t));
    for (i = 0; i < 3 * nv; i++) {
        double x = rng_double(&seed);
        m.V[i] = floats ? (double)(float)x : x;
    }
    for (i = 0; i < 3 * nt; i++)
        m.T[i] = (uint32_t)(rng_next(&seed) % nv);
    if (nv > 2) {
        m.V[0] = -0.0;       /* sign of zero must survive */
        m.V[1] = floats ? (double)0.1f : 0.1; /* not a dyadic fraction */
        m.V[2] = floats ? (double)1e-30f : 4.9406564584124654e-324; /* tiny / subnormal */
        m.V[3] = floats ? (double)3.0e38f : 1.7976931348623157e308;
    }
    return m;
}

/* ---- hostile files ----------------------------------------------------------------------- */

typedef struct hostile_case {
    const char *file;
    svam_status status;
    const char *defect;  /* substring of the message naming the defect */
    const char *where;   /* substring naming the line or triangle ("" = none applies) */
} hostile_case;

static const hostile_case hostile_cases[] = {
    {"empty.stl", SVAM_E_PARSE, "empty file", ""},
    {"empty.obj", SVAM_E_PARSE, "empty file", ""},
    {"whitespace_only.stl", SVAM_E_PARSE, "not an STL file", ""},
    {"short_header.stl", SVAM_E_PARSE, "shorter than the 84-byte header", ""},
    {"truncated_binary.stl", SVAM_E_PARSE, "truncated binary STL", "triangle 1 is incomplete"},
    {"count_overflow.stl", SVAM_E_PARSE, "truncated binary STL", "4294967295 triangles"},
    {"count_mismatch_trailing.stl", SVAM_E_PARSE, "size mismatch", "50 trailing bytes"},
    {"binary_zero_count.stl", SVAM_E_PARSE, "no triangles", ""},
    {"binary_nan.stl", SVAM_E_PARSE, "non-finite coordinate (NaN)", "triangle 1: vertex 2"},
    {"binary_inf.stl", SVAM_E_PARSE, "non-finite coordinate (Inf)", "triangle 0: vertex 1"},
    {"solid_header_truncated_binary.stl", SVAM_E_PARSE, "truncated binary STL", "2 triangles"},
    {"ascii_nan.stl", SVAM_E_PARSE, "'nan' is not a finite number", "line 12: triangle 1"},
    {"ascii_overflow_number.stl", SVAM_E_PARSE, "'1e999' is not a finite number", "line 5"},
    {"ascii_missing_endloop.stl", SVAM_E_PARSE, "expected 'endloop', found 'endfacet'", "line 7"},
    {"ascii_two_vertices.stl", SVAM_E_PARSE, "expected 'vertex', found 'endloop'", "line 6"},
    {"ascii_truncated.stl", SVAM_E_PARSE, "unexpected end of file, expected a number",
     "line 11"},
    {"ascii_missing_endsolid.stl", SVAM_E_PARSE, "missing 'endsolid'", "started at line 1"},
    {"ascii_bad_number.stl", SVAM_E_PARSE, "expected a number, found 'abc'", "line 5"},
    {"ascii_hex_float.stl", SVAM_E_PARSE, "expected a number, found '0x1p3'", "line 5"},
    {"ascii_no_facets.stl", SVAM_E_PARSE, "no triangles", ""},
    {"ascii_garbage_after.stl", SVAM_E_PARSE, "expected 'solid', found 'hello'", "line 10"},
    {"ascii_facet_without_normal.stl", SVAM_E_PARSE, "expected 'normal', found '0'", "line 2"},
    {"obj_index_zero.obj", SVAM_E_PARSE, "vertex index 0 is invalid", "line 4"},
    {"obj_index_out_of_range.obj", SVAM_E_PARSE, "vertex index 5 out of range (3 defined",
     "line 5"},
    {"obj_negative_out_of_range.obj", SVAM_E_PARSE, "vertex index -4 out of range", "line 4"},
    {"obj_huge_index.obj", SVAM_E_PARSE, "out of range", "line 4"},
    {"obj_forward_reference.obj", SVAM_E_PARSE, "vertex index 3 out of range (2 defined",
     "line 3"},
    {"obj_nan.obj", SVAM_E_PARSE, "coordinate 'nan' is not a finite number", "line 2: vertex 2"},
    {"obj_inf.obj", SVAM_E_PARSE, "coordinate '-inf' is not a finite number", "line 3"},
    {"obj_two_coords.obj", SVAM_E_PARSE, "vertex with 2 coordinates", "line 2"},
    {"obj_face_two_vertices.obj", SVAM_E_PARSE, "face with 2 vertices", "line 4"},
    {"obj_bad_corner.obj", SVAM_E_PARSE, "bad face corner '1/1/x'", "line 5"},
    {"obj_texture_out_of_range.obj", SVAM_E_PARSE, "texture index 2 out of range", "line 5"},
    {"obj_normal_zero.obj", SVAM_E_PARSE, "normal index 0 is invalid", "line 5"},
    {"obj_no_faces.obj", SVAM_E_PARSE, "no faces", ""},
    {"obj_unknown_statement.obj", SVAM_E_PARSE, "unknown OBJ statement 'bogus'", "line 4"},
    {"obj_bad_number.obj", SVAM_E_PARSE, "expected a number, found '0,5'", "line 3"},
    {"random_text.txt", SVAM_E_PARSE, "not a mesh file", ""},
    {"not_a_mesh.png", SVAM_E_PARSE, "not a mesh file", ""},
    {"png_renamed.stl", SVAM_E_PARSE, "binary STL", ""},
    {"png_renamed.obj", SVAM_E_PARSE, "unknown OBJ statement '?PNG", "line 1"},
    {"zip_archive.3mf", SVAM_E_UNSUPPORTED, "zip archive (3MF?)", ""},
    {"obj_renamed.stl", SVAM_E_PARSE, "text that does not start with 'solid' (found '#')", ""},
};

static void check_hostile(const hostile_case *h, int from_memory)
{
    char path[4096];
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    svam_status s;
    test_ctx_init(&ctx, &ta);
    snprintf(path, sizeof path, "%s/io/hostile/%s", test_srcdir(), h->file);
    memset(&m, 0xab, sizeof m);
    if (from_memory) {
        size_t n;
        unsigned char *data = slurp(path, &n);
        CHECK_MSG(data != NULL, "cannot read %s", path);
        s = svam_io_read_mesh_memory(&ctx, data, n, path, SVAM_FORMAT_AUTO, NULL, &m);
        free(data);
    } else {
        s = svam_io_read_mesh(&ctx, path, NULL, &m);
    }
    CHECK_MSG(s == h->status, "%s: status %s, message \"%s\"", h->file, svam_status_name(s),
              ctx.message);
    CHECK_MSG(strstr(ctx.message, h->file) != NULL, "%s: file not named in \"%s\"", h->file,
              ctx.message);
    CHECK_MSG(strstr(ctx.message, h->defect) != NULL, "%s: defect '%s' not in \"%s\"", h->file,
              h->defect, ctx.message);
    CHECK_MSG(strstr(ctx.message, h->where) != NULL, "%s: place '%s' not in \"%s\"", h->file,
              h->where, ctx.message);
    CHECK(mesh_is_zeroed(&m));
    CHECK_NO_LEAKS(&ta);
}

TEST(io_hostile_files_fail_with_status_file_place_and_defect)
{
    size_t i;
    CHECK(N_CASES(hostile_cases) >= 25);
    for (i = 0; i < N_CASES(hostile_cases); i++)
        check_hostile(&hostile_cases[i], 0);
}

TEST(io_hostile_buffers_fail_the_same_from_memory)
{
    size_t i;
    for (i = 0; i < N_CASES(hostile_cases); i++)
        check_hostile(&hostile_cases[i], 1);
}

TEST(io_missing_file_and_directory_are_io_errors)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    char path[4096];
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), "does_not_exist.stl");
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, NULL, &m), SVAM_E_IO);
    CHECK(strstr(ctx.message, "does_not_exist.stl") && strstr(ctx.message, "cannot open"));
    CHECK(strstr(ctx.message, strerror(ENOENT)) != NULL);
    CHECK(mesh_is_zeroed(&m));
    CHECK_STATUS(svam_io_read_mesh(&ctx, test_tmpdir(), NULL, &m), SVAM_E_IO);
    CHECK(strstr(ctx.message, "is a directory") && strstr(ctx.message, test_tmpdir()));
    CHECK(mesh_is_zeroed(&m));
    CHECK_NO_LEAKS(&ta);
}

/* ---- well-formed input ----------------------------------------------------------------- */

static svam_status read_text(svam_ctx *ctx, const char *text, const char *name, svam_mesh *m)
{
    return svam_io_read_mesh_memory(ctx, text, strlen(text), name, SVAM_FORMAT_AUTO, NULL, m);
}

TEST(io_ascii_stl_multiple_solids_concatenate_unwelded)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    size_t i;
    const char *text = "solid first part\n"
                       "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                       "endloop\nendfacet\nendsolid first part\n"
                       "solid second\n"
                       "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
                       "endloop\nendfacet\n"
                       "facet normal 0 0 1\nouter loop\nvertex 0 0 2\nvertex 1 0 2\nvertex 0 1 2.5\n"
                       "endloop\nendfacet\nendsolid\n";
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "multi.stl", &m), SVAM_OK);
    CHECK(m.nt == 3 && m.nv == 9);
    for (i = 0; i < 9; i++)
        CHECK(m.T[i] == i); /* not welded: the mesh core welds */
    CHECK(m.V[3 * 8 + 2] == 2.5);
    CHECK(m.V[3 * 3] == 0 && m.V[3 * 4] == 1);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(io_ascii_stl_accepts_any_whitespace_case_and_crlf)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    const char *text = "  SOLID Loud\r\n\tFacet  NORMAL nan -nan inf\r\n   Outer\tLoop\r\n"
                       "VERTEX +1.5e0 -2 .25\r\n vertex 1. 1E+1 1e-1\r\n\r\n"
                       "   vertex 0 0\r\n 3\r\nENDLOOP ENDFACET\r\nEndSolid Loud";
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "loud.stl", &m), SVAM_OK);
    CHECK(m.nt == 1);
    if (m.nt == 1) {
        CHECK(m.V[0] == 1.5 && m.V[1] == -2 && m.V[2] == 0.25);
        CHECK(m.V[3] == 1.0 && m.V[4] == 10.0 && m.V[5] == 0.1);
        CHECK(m.V[6] == 0 && m.V[7] == 0 && m.V[8] == 3);
    }
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* A binary STL whose header begins with "solid" is still binary when the size fits. */
TEST(io_binary_stl_starting_with_solid_is_read_as_binary)
{
    unsigned char buf[84 + 50];
    float v[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    int k;
    memset(buf, ' ', 80);
    memcpy(buf, "solid ascii-looking header of a binary file", 43);
    buf[80] = 1;
    buf[81] = buf[82] = buf[83] = 0;
    for (k = 0; k < 12; k++) {
        uint32_t u;
        memcpy(&u, &v[k], 4);
        buf[84 + 4 * k] = (unsigned char)(u & 0xff);
        buf[85 + 4 * k] = (unsigned char)(u >> 8 & 0xff);
        buf[86 + 4 * k] = (unsigned char)(u >> 16 & 0xff);
        buf[87 + 4 * k] = (unsigned char)(u >> 24 & 0xff);
    }
    buf[132] = buf[133] = 0;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_io_read_mesh_memory(&ctx, buf, sizeof buf, "solid.stl", SVAM_FORMAT_AUTO,
                                          NULL, &m),
                 SVAM_OK);
    CHECK(m.nt == 1 && m.nv == 3);
    if (m.nt == 1)
        CHECK(m.V[3] == 1 && m.V[7] == 1 && m.V[0] == 0);
    svam_mesh_free(&ctx, &m);
    /* Forced ASCII refuses it (NUL bytes) instead of guessing. */
    CHECK_STATUS(svam_io_read_mesh_memory(&ctx, buf, sizeof buf, "solid.stl",
                                          SVAM_FORMAT_STL_ASCII, NULL, &m),
                 SVAM_E_PARSE);
    CHECK(strstr(ctx.message, "NUL") != NULL);
    CHECK_NO_LEAKS(&ta);
}

TEST(io_obj_accepts_every_corner_form_and_negative_indices)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    const char *text = "# corners\nmtllib a.mtl\no thing\ng group\ns 1\nusemtl red\n"
                       "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1 1.0\nv 1 1 1 0.5 0.5 0.5\n"
                       "vt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 0 1 0\n"
                       "f 1 2 3\n"
                       "f 1/1 2/2 4/3\n"
                       "f 1//1 3//2 4//1\n"
                       "f 2/1/1 3/2/2 4/3/1\n"
                       "f -5 -4 -1\n"
                       "f -5/-3 -4/-2/-1 -3/-1/-2\n";
    static const uint32_t want[] = {0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3, 0, 1, 4, 0, 1, 2};
    size_t i;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "forms.obj", &m), SVAM_OK);
    CHECK(m.nv == 5 && m.nt == 6);
    if (m.nt == 6)
        for (i = 0; i < 18; i++)
            CHECK_MSG(m.T[i] == want[i], "T[%zu] = %u, want %u", i, (unsigned)m.T[i],
                      (unsigned)want[i]);
    if (m.nv == 5)
        CHECK(m.V[3 * 4] == 1 && m.V[3 * 4 + 1] == 1 && m.V[3 * 4 + 2] == 1);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(io_obj_polygons_are_fan_split_from_the_first_corner)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    const char *text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\n"
                       "f 1 2 3 4\n"
                       "f 5 4 3 2 1\n";
    static const uint32_t want[] = {0, 1, 2, 0, 2, 3, 4, 3, 2, 4, 2, 1, 4, 1, 0};
    size_t i;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "quads.obj", &m), SVAM_OK);
    CHECK(m.nt == 5);
    if (m.nt == 5)
        for (i = 0; i < 15; i++)
            CHECK(m.T[i] == want[i]);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(io_obj_comments_crlf_and_line_continuations)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    const char *text = "# header comment\r\n\r\n"
                       "v 0 0 0 # trailing comment\r\n"
                       "v 1 \\\r\n  0 0\r\n"
                       "v 0 1 0\r\n"
                       "f 1 \\\n 2 3\r\n"
                       "f 3 2 1#no space before the comment";
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "crlf.obj", &m), SVAM_OK);
    CHECK(m.nv == 3 && m.nt == 2);
    if (m.nt == 2)
        CHECK(m.V[3] == 1 && m.T[3] == 2 && m.T[5] == 0);
    svam_mesh_free(&ctx, &m);
    /* Lines are still counted across continuations. */
    CHECK_STATUS(read_text(&ctx, "v 0 0 0\nv 1 \\\n 0 0\nv 0 1 0\nf 1 2 9\n", "cont.obj", &m),
                 SVAM_E_PARSE);
    CHECK(strstr(ctx.message, "line 5") != NULL);
    CHECK_NO_LEAKS(&ta);
}

/* A format-less name is recognised by content. */
TEST(io_format_is_detected_from_content_without_extension)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, "# obj\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "noext", &m),
                 SVAM_OK);
    CHECK(m.nt == 1 && m.nv == 3);
    svam_mesh_free(&ctx, &m);
    CHECK_STATUS(read_text(&ctx,
                           "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                           "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n",
                           NULL, &m),
                 SVAM_OK);
    CHECK(m.nt == 1 && m.nv == 3);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

/* ---- limits and huge lines ------------------------------------------------------------- */

TEST(io_larger_than_limits_gives_limit_status)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, big = random_mesh(50, 1000, 1, 7);
    svam_read_options opt;
    char path[4096];
    const char *names[3] = {"big_bin.stl", "big_ascii.stl", "big.obj"};
    const svam_mesh_format fmts[3] = {SVAM_FORMAT_STL_BINARY, SVAM_FORMAT_STL_ASCII,
                                      SVAM_FORMAT_OBJ};
    int i;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 3; i++) {
        path_in(path, sizeof path, fresh_tmpdir(), names[i]);
        CHECK_STATUS(svam_io_write_mesh(&ctx, path, &big, fmts[i]), SVAM_OK);
        svam_read_options_init(&opt);
        opt.max_triangles = 999;
        CHECK_STATUS(svam_io_read_mesh(&ctx, path, &opt, &m), SVAM_E_LIMIT);
        CHECK_MSG(strstr(ctx.message, "999") && strstr(ctx.message, "max_triangles") &&
                      strstr(ctx.message, names[i]),
                  "%s", ctx.message);
        CHECK(mesh_is_zeroed(&m));
        opt.max_triangles = 1000;
        CHECK_STATUS(svam_io_read_mesh(&ctx, path, &opt, &m), SVAM_OK);
        CHECK(m.nt == 1000);
        svam_mesh_free(&ctx, &m);
        svam_read_options_init(&opt);
        opt.max_file_bytes = 1000;
        CHECK_STATUS(svam_io_read_mesh(&ctx, path, &opt, &m), SVAM_E_LIMIT);
        CHECK_MSG(strstr(ctx.message, "limit of 1000 bytes") != NULL, "%s", ctx.message);
        CHECK(mesh_is_zeroed(&m));
    }
    svam_read_options_init(&opt);
    opt.max_vertices = 49;
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, &opt, &m), SVAM_E_LIMIT);
    CHECK(strstr(ctx.message, "max_vertices") != NULL);
    /* An options struct of another size (another header's) is refused, naming it
     * (common.h's one struct_size rule), before the file is opened. */
    opt.struct_size = sizeof(size_t) * 2;
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, &opt, &m), SVAM_E_INVALID_ARG);
    CHECK_MSG(strstr(ctx.message, "svam_read_options") != NULL, "%s", ctx.message);
    CHECK(mesh_is_zeroed(&m));
    CHECK_NO_LEAKS(&ta);
    free(big.V);
    free(big.T);
}

static char *repeated(size_t n, char c)
{
    char *s = (char *)malloc(n + 1);
    if (!s)
        return NULL;
    memset(s, c, n);
    s[n] = '\0';
    return s;
}

TEST(io_megabyte_lines_are_read_or_refused_without_choking)
{
    const size_t n = 4u << 20;
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    char *line = repeated(n, 'x');
    size_t len = n + 256;
    char *text = (char *)malloc(len);
    if (!text || !line) {
        CHECK(text != NULL && line != NULL);
        free(text), free(line);
        return;
    }
    test_ctx_init(&ctx, &ta);
    /* A 4 MB comment is skipped. */
    snprintf(text, len, "#%s\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", line);
    CHECK_STATUS(read_text(&ctx, text, "long_comment.obj", &m), SVAM_OK);
    CHECK(m.nt == 1);
    svam_mesh_free(&ctx, &m);
    /* A 4 MB statement name is refused, shown shortened. */
    snprintf(text, len, "v 0 0 0\n%s 1 2\n", line);
    CHECK_STATUS(read_text(&ctx, text, "long_word.obj", &m), SVAM_E_PARSE);
    CHECK(strstr(ctx.message, "line 2: unknown OBJ statement 'xxxxxxxxxxxxxxxxxxxxxxxx...'"));
    CHECK(strlen(ctx.message) < 200);
    /* A 4 MB number is refused as too long. */
    memset(line, '1', n);
    snprintf(text, len, "solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 %s\n", line);
    CHECK_STATUS(read_text(&ctx, text, "long_number.stl", &m), SVAM_E_PARSE);
    CHECK(strstr(ctx.message, "line 4: number too long (4194304 characters)"));
    /* Blank space of megabytes between tokens is just whitespace. */
    memset(line, ' ', n);
    snprintf(text, len,
             "solid a\nfacet normal 0 0 1%s\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
             "vertex 0 1 0\nendloop\nendfacet\nendsolid\n",
             line);
    CHECK_STATUS(read_text(&ctx, text, "long_blank.stl", &m), SVAM_OK);
    CHECK(m.nt == 1);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
    free(line);
    free(text);
}

/* ---- round trips ----------------------------------------------------------------------- */

/* Reading back an STL soup: triangle t's corners are the written mesh's corners. */
static void check_soup_equals(const svam_mesh *got, const svam_mesh *want)
{
    size_t t, bad = 0;
    int c, k;
    CHECK(got->nt == want->nt && got->nv == 3 * want->nt);
    if (got->nt != want->nt)
        return;
    for (t = 0; t < want->nt; t++)
        for (c = 0; c < 3; c++)
            for (k = 0; k < 3; k++)
                if (!same_double(got->V[9 * t + 3 * (size_t)c + (size_t)k],
                                 want->V[3 * (size_t)want->T[3 * t + (size_t)c] + (size_t)k]))
                    bad++;
    CHECK_MSG(bad == 0, "%zu coordinates differ", bad);
}

static void round_trip_stl(svam_mesh_format fmt, const char *name, int floats)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, w = random_mesh(300, 500, floats, 42);
    char path[4096];
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), name);
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &w, fmt), SVAM_OK);
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, NULL, &m), SVAM_OK);
    check_soup_equals(&m, &w);
    svam_mesh_free(&ctx, &m);
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
    free(w.V);
    free(w.T);
}

TEST(io_binary_stl_round_trip_keeps_float_coordinates_exactly)
{
    round_trip_stl(SVAM_FORMAT_STL_BINARY, "rt.stl", 1);
}

TEST(io_ascii_stl_round_trip_keeps_double_coordinates_exactly)
{
    round_trip_stl(SVAM_FORMAT_STL_ASCII, "rt_ascii.stl", 0);
}

TEST(io_obj_round_trip_keeps_coordinates_and_indexing_exactly)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, w = random_mesh(300, 500, 0, 9);
    char path[4096];
    size_t i, bad = 0;
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), "rt.obj");
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &w, SVAM_FORMAT_AUTO), SVAM_OK);
    CHECK_STATUS(svam_io_read_mesh(&ctx, path, NULL, &m), SVAM_OK);
    CHECK(m.nv == w.nv && m.nt == w.nt);
    if (m.nv == w.nv && m.nt == w.nt) {
        for (i = 0; i < 3 * w.nv; i++)
            bad += !same_double(m.V[i], w.V[i]);
        for (i = 0; i < 3 * w.nt; i++)
            bad += m.T[i] != w.T[i];
    }
    CHECK_MSG(bad == 0, "%zu values differ", bad);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
    free(w.V);
    free(w.T);
}

TEST(io_binary_stl_has_unit_right_hand_normals_and_no_solid_header)
{
    svam_ctx ctx;
    svam_mesh o = octahedron();
    char path[4096];
    size_t n, t;
    unsigned char *d;
    svam_ctx_init(&ctx);
    path_in(path, sizeof path, fresh_tmpdir(), "octa.stl");
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_AUTO), SVAM_OK);
    d = slurp(path, &n);
    CHECK(d && n == 84 + 50 * 8);
    if (!d || n != 84 + 50 * 8) {
        free(d);
        return;
    }
    CHECK(memcmp(d, "solid", 5) != 0);
    CHECK(d[80] == 8 && d[81] == 0);
    for (t = 0; t < 8; t++) {
        float nf[3];
        double c[3] = {0, 0, 0}, dot = 0;
        int k;
        memcpy(nf, d + 84 + 50 * t, 12); /* little-endian host assumed by this check */
        for (k = 0; k < 3; k++) {
            c[k] = (octa_V[3 * octa_T[3 * t] + k] + octa_V[3 * octa_T[3 * t + 1] + k] +
                    octa_V[3 * octa_T[3 * t + 2] + k]) / 3;
            dot += c[k] * nf[k];
        }
        CHECK_NEAR(sqrt((double)nf[0] * nf[0] + (double)nf[1] * nf[1] + (double)nf[2] * nf[2]),
                   1.0, 1e-6);
        CHECK(dot > 0); /* outward for a convex solid around the origin */
    }
    free(d);
}

TEST(io_writers_give_identical_bytes_every_time)
{
    svam_ctx ctx;
    svam_mesh w = random_mesh(100, 200, 1, 3);
    char a[4096], b[4096];
    const char *ext[3] = {"stl", "stl", "obj"};
    const svam_mesh_format f[3] = {SVAM_FORMAT_STL_BINARY, SVAM_FORMAT_STL_ASCII,
                                   SVAM_FORMAT_OBJ};
    int i;
    svam_ctx_init(&ctx);
    for (i = 0; i < 3; i++) {
        char na[64], nb[64];
        snprintf(na, sizeof na, "a%d.%s", i, ext[i]);
        snprintf(nb, sizeof nb, "b%d.%s", i, ext[i]);
        path_in(a, sizeof a, fresh_tmpdir(), na);
        path_in(b, sizeof b, test_tmpdir(), nb);
        CHECK_STATUS(svam_io_write_mesh(&ctx, a, &w, f[i]), SVAM_OK);
        CHECK_STATUS(svam_io_write_mesh(&ctx, b, &w, f[i]), SVAM_OK);
        CHECK(same_file_bytes(a, b));
    }
    free(w.V);
    free(w.T);
}

TEST(io_writers_refuse_invalid_meshes_and_write_nothing)
{
    svam_ctx ctx;
    test_alloc ta;
    double V[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t T[3] = {0, 1, 3};
    svam_mesh m;
    char path[4096];
    struct stat st;
    test_ctx_init(&ctx, &ta);
    m.V = V;
    m.T = T;
    m.nv = 3;
    m.nt = 1;
    path_in(path, sizeof path, fresh_tmpdir(), "bad.stl");
    unlink(path);
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &m, SVAM_FORMAT_AUTO), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "triangle 0 references vertex 3") != NULL);
    T[2] = 2;
    V[4] = NAN;
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &m, SVAM_FORMAT_AUTO), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "vertex 1 has a non-finite coordinate (NaN)") != NULL);
    V[4] = 1e39;
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &m, SVAM_FORMAT_STL_BINARY), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "float range") != NULL);
    CHECK(stat(path, &st) != 0); /* nothing was written */
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &m, SVAM_FORMAT_STL_ASCII), SVAM_OK);
    path_in(path, sizeof path, test_tmpdir(), "bad.ply");
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &m, SVAM_FORMAT_AUTO), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "extension") != NULL);
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
}

/* ---- allocation failure ---------------------------------------------------------------- */

/* Run reader(k) failing the k-th allocation for k = 1, 2, ... until it succeeds. */
static void nomem_loop_read(const char *path, const void *data, size_t n, const char *name)
{
    long k;
    int done = 0;
    for (k = 1; k < 10000 && !done; k++) {
        svam_ctx ctx;
        test_alloc ta;
        svam_mesh m;
        svam_status s;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        if (path)
            s = svam_io_read_mesh(&ctx, path, NULL, &m);
        else
            s = svam_io_read_mesh_memory(&ctx, data, n, name, SVAM_FORMAT_AUTO, NULL, &m);
        if (s == SVAM_OK) {
            CHECK(m.nt > 0);
            svam_mesh_free(&ctx, &m);
            done = 1;
        } else {
            CHECK_MSG(s == SVAM_E_NOMEM, "%s at k=%ld: %s", path ? path : name, k, ctx.message);
            CHECK(mesh_is_zeroed(&m));
        }
        CHECK_MSG(ta.live_blocks == 0, "%s: k=%ld leaked %ld blocks", path ? path : name, k,
                  ta.live_blocks);
    }
    CHECK(done);
}

TEST(io_every_reader_survives_failure_of_every_allocation)
{
    svam_ctx ctx;
    svam_mesh w = random_mesh(60, 150, 1, 5);
    char path[4096];
    const char *names[3] = {"nm_bin.stl", "nm_ascii.stl", "nm.obj"};
    const svam_mesh_format f[3] = {SVAM_FORMAT_STL_BINARY, SVAM_FORMAT_STL_ASCII,
                                   SVAM_FORMAT_OBJ};
    const char *quads = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nf 1 2 3 4\n"
                        "f 5 4 3 2 1\nf 1/1 2/1 3/1\n";
    const char *vrml = "#VRML V2.0 utf8\nDEF M Material { }\nDEF T Transform { rotation 1 1 0 "
                       "0.5 children [ DEF S Shape { geometry IndexedFaceSet { coordIndex "
                       "[0 2 1 -1 0 1 3] coord Coordinate { point [0 0 0, 1 0 0, 0 1 0, 0 0 1] }"
                       " } } ] }\nSwitch { whichChoice 0 choice [ USE T ] }\n";
    int i;
    svam_ctx_init(&ctx);
    for (i = 0; i < 3; i++) {
        size_t n;
        unsigned char *d;
        path_in(path, sizeof path, fresh_tmpdir(), names[i]);
        CHECK_STATUS(svam_io_write_mesh(&ctx, path, &w, f[i]), SVAM_OK);
        nomem_loop_read(path, NULL, 0, NULL);
        d = slurp(path, &n);
        nomem_loop_read(NULL, d, n, names[i]);
        free(d);
    }
    nomem_loop_read(NULL, quads, strlen(quads), "quads.obj");
    nomem_loop_read(NULL, vrml, strlen(vrml), "nomem.wrl");
    free(w.V);
    free(w.T);
}

TEST(io_every_writer_survives_failure_of_every_allocation)
{
    svam_mesh w = random_mesh(30, 40, 1, 11);
    double pu[4] = {0, 1, 2, 3}, cg[3] = {1, 2, 3};
    uint32_t T[4] = {0, 1, 2, 3};
    int32_t reg[1] = {5};
    svam_tetmesh tm;
    svam_vtk_field pf = {"u", pu, 1}, cf = {"grad", cg, 3};
    const char *names[6] = {"w.stl", "w_ascii.stl", "w.obj", "w.vtk", "w.3mf", "w.png"};
    svam_3mf_part part;
    const uint8_t rgb[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    const svam_mesh_format f[3] = {SVAM_FORMAT_STL_BINARY, SVAM_FORMAT_STL_ASCII,
                                   SVAM_FORMAT_OBJ};
    char path[4096];
    int i;
    memset(&tm, 0, sizeof tm);
    tm.V = w.V;
    tm.nv = 4;
    tm.T = T;
    tm.nt = 1;
    tm.region = reg;
    memset(&part, 0, sizeof part);
    part.mesh = &w;
    for (i = 0; i < 6; i++) {
        long k;
        int done = 0;
        path_in(path, sizeof path, fresh_tmpdir(), names[i]);
        for (k = 1; k < 1000 && !done; k++) {
            svam_ctx ctx;
            test_alloc ta;
            svam_status s;
            test_ctx_init(&ctx, &ta);
            ta.fail_at = k;
            if (i < 3)
                s = svam_io_write_mesh(&ctx, path, &w, f[i]);
            else if (i == 3)
                s = svam_io_write_vtk(&ctx, path, &tm, &pf, 1, &cf, 1);
            else if (i == 4)
                s = svam_io_write_3mf(&ctx, path, NULL, &part, 1);
            else
                s = svam_io_write_png(&ctx, path, 2, 2, rgb);
            if (s == SVAM_OK)
                done = 1;
            else
                CHECK_MSG(s == SVAM_E_NOMEM, "%s k=%ld: %s", names[i], k, ctx.message);
            CHECK_NO_LEAKS(&ta);
            CHECK(leftovers(test_tmpdir()) == 0);
        }
        CHECK(done);
    }
    free(w.V);
    free(w.T);
}

/* ---- all-or-nothing writing ------------------------------------------------------------ */

typedef struct fail_hook {
    long budget;     /* bytes that may still be written; then ENOSPC */
    int renames;     /* renames that may still succeed; then EXDEV (-1 = unlimited) */
} fail_hook;

static long failing_write(void *user, int fd, const void *buf, size_t n)
{
    fail_hook *h = (fail_hook *)user;
    ssize_t got;
    if (h->budget <= 0) {
        errno = ENOSPC;
        return -1;
    }
    if ((long)n > h->budget)
        n = (size_t)h->budget;
    got = write(fd, buf, n);
    if (got > 0)
        h->budget -= (long)got;
    return (long)got;
}

static int failing_rename(void *user, const char *from, const char *to)
{
    fail_hook *h = (fail_hook *)user;
    if (h->renames == 0) {
        errno = EXDEV;
        return -1;
    }
    if (h->renames > 0)
        h->renames--;
    return rename(from, to);
}

TEST(io_failure_midway_keeps_the_earlier_file_byte_identical)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh o = octahedron(), w = random_mesh(2000, 4000, 0, 1);
    char path[4096], copy[4096];
    svam_io_hooks hooks;
    fail_hook fh;
    svam_io_txn *t;
    svam_io_writer *wr;
    svam_status s;
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), "keep.stl");
    path_in(copy, sizeof copy, test_tmpdir(), "keep_copy.stl");
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_STL_ASCII), SVAM_OK);
    CHECK_STATUS(svam_io_write_mesh(&ctx, copy, &o, SVAM_FORMAT_STL_ASCII), SVAM_OK);
    fh.budget = 100000; /* the big mesh needs ~ 1 MB */
    fh.renames = -1;
    hooks.write_fn = failing_write;
    hooks.rename_fn = failing_rename;
    hooks.user = &fh;
    CHECK_STATUS(svam_io_txn_begin(&ctx, &hooks, &t), SVAM_OK);
    CHECK_STATUS(svam_io_txn_add(t, path, &wr), SVAM_OK);
    s = svam_io_write_mesh_to(wr, &w, SVAM_FORMAT_STL_ASCII);
    CHECK_STATUS(s, SVAM_E_IO);
    CHECK(strstr(ctx.message, "keep.stl: write failed") && strstr(ctx.message, strerror(ENOSPC)));
    /* Errors are sticky, and commit reports the failure. */
    CHECK_STATUS(svam_io_puts(wr, "more"), SVAM_E_IO);
    CHECK_STATUS(svam_io_txn_commit(t), SVAM_E_IO);
    CHECK(same_file_bytes(path, copy));
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
    free(w.V);
    free(w.T);
}

TEST(io_transaction_replaces_all_files_or_none)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh o = octahedron();
    char p[3][4096], c[3][4096];
    const char *names[3] = {"m1.stl", "m2.obj", "report.json"};
    svam_io_hooks hooks;
    fail_hook fh;
    int fail_rename, i;
    test_ctx_init(&ctx, &ta);
    fresh_tmpdir();
    for (i = 0; i < 2; i++) {
        char cn[64];
        path_in(p[i], sizeof p[i], test_tmpdir(), names[i]);
        snprintf(cn, sizeof cn, "old_%s", names[i]);
        path_in(c[i], sizeof c[i], test_tmpdir(), cn);
        CHECK_STATUS(svam_io_write_mesh(&ctx, p[i], &o, SVAM_FORMAT_AUTO), SVAM_OK);
        CHECK_STATUS(svam_io_write_mesh(&ctx, c[i], &o, SVAM_FORMAT_AUTO), SVAM_OK);
    }
    path_in(p[2], sizeof p[2], test_tmpdir(), names[2]); /* did not exist before */
    /* Fail the 1st, 2nd, then 3rd rename: every time the old state survives. */
    for (fail_rename = 0; fail_rename <= 3; fail_rename++) {
        svam_io_txn *t;
        svam_io_writer *w[3];
        svam_mesh big = random_mesh(10, 10, 1, (uint64_t)fail_rename + 100);
        svam_status s;
        struct stat st;
        fh.budget = 1L << 30;
        fh.renames = fail_rename;
        hooks.write_fn = NULL;
        hooks.rename_fn = failing_rename;
        hooks.user = &fh;
        CHECK_STATUS(svam_io_txn_begin(&ctx, &hooks, &t), SVAM_OK);
        for (i = 0; i < 3; i++)
            CHECK_STATUS(svam_io_txn_add(t, p[i], &w[i]), SVAM_OK);
        {
            svam_io_writer *dup;
            CHECK_STATUS(svam_io_txn_add(t, p[1], &dup), SVAM_E_INVALID_ARG); /* twice */
            CHECK(dup == NULL);
        }
        CHECK_STATUS(svam_io_write_mesh_to(w[0], &big, SVAM_FORMAT_AUTO), SVAM_OK);
        CHECK_STATUS(svam_io_write_mesh_to(w[1], &big, SVAM_FORMAT_AUTO), SVAM_OK);
        CHECK_STATUS(svam_io_printf(w[2], "{\"layers\": %d}\n", 8), SVAM_OK);
        s = svam_io_txn_commit(t);
        if (fail_rename < 3) {
            CHECK_STATUS(s, SVAM_E_IO);
            CHECK(strstr(ctx.message, names[fail_rename]) && strstr(ctx.message, "rename"));
            CHECK(same_file_bytes(p[0], c[0]));
            CHECK(same_file_bytes(p[1], c[1]));
            CHECK(stat(p[2], &st) != 0);
        } else {
            svam_mesh m;
            CHECK_STATUS(s, SVAM_OK);
            CHECK_STATUS(svam_io_read_mesh(&ctx, p[1], NULL, &m), SVAM_OK);
            CHECK(m.nt == 10 && same_double(m.V[5], big.V[5]));
            svam_mesh_free(&ctx, &m);
            CHECK(!same_file_bytes(p[0], c[0]));
            CHECK(stat(p[2], &st) == 0 && st.st_size == 14);
        }
        CHECK(leftovers(test_tmpdir()) == 0);
        free(big.V);
        free(big.T);
    }
    CHECK_NO_LEAKS(&ta);
}

TEST(io_write_to_dev_full_fails_cleanly)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh w = random_mesh(1000, 3000, 1, 2);
    struct stat st;
    test_ctx_init(&ctx, &ta);
    if (stat("/dev/full", &st) != 0 || !S_ISCHR(st.st_mode)) {
        fprintf(stderr, "no /dev/full here: skipped\n");
        free(w.V);
        free(w.T);
        return;
    }
    CHECK_STATUS(svam_io_write_mesh(&ctx, "/dev/full", &w, SVAM_FORMAT_STL_BINARY), SVAM_E_IO);
    CHECK(strstr(ctx.message, "/dev/full") && strstr(ctx.message, strerror(ENOSPC)));
    CHECK(stat("/dev/full", &st) == 0 && S_ISCHR(st.st_mode)); /* not replaced */
    CHECK(leftovers("/dev") == 0);
    CHECK_NO_LEAKS(&ta);
    free(w.V);
    free(w.T);
}

TEST(io_write_into_missing_or_unwritable_directory_fails_cleanly)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh o = octahedron();
    char dir[4096], path[4096];
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), "no/such/dir/out.stl");
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_AUTO), SVAM_E_IO);
    CHECK(strstr(ctx.message, "out.stl") && strstr(ctx.message, "temporary") &&
          strstr(ctx.message, strerror(ENOENT)));
    if (geteuid() != 0) {
        path_in(dir, sizeof dir, test_tmpdir(), "readonly");
        mkdir(dir, 0755);
        chmod(dir, 0555);
        path_in(path, sizeof path, dir, "out.stl");
    } else {
        /* root writes anywhere on a normal file system; /proc refuses new files. */
        snprintf(path, sizeof path, "/proc/svam-io-test-out.stl");
    }
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_AUTO), SVAM_E_IO);
    CHECK(strstr(ctx.message, "out.stl: cannot create a temporary file") != NULL);
    CHECK(access(path, F_OK) != 0);
    /* A directory as the target. */
    CHECK_STATUS(svam_io_write_mesh(&ctx, test_tmpdir(), &o, SVAM_FORMAT_STL_ASCII), SVAM_E_IO);
    CHECK(strstr(ctx.message, "is a directory") != NULL);
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
}

TEST(io_overwrite_keeps_the_earlier_file_mode)
{
    svam_ctx ctx;
    svam_mesh o = octahedron();
    char path[4096];
    struct stat st;
    svam_ctx_init(&ctx);
    path_in(path, sizeof path, fresh_tmpdir(), "mode.obj");
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_AUTO), SVAM_OK);
    chmod(path, 0640);
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_AUTO), SVAM_OK);
    CHECK(stat(path, &st) == 0 && (st.st_mode & 0777) == 0640);
}

/* ---- VTK ------------------------------------------------------------------------------- */

TEST(io_vtk_writes_points_tets_and_named_fields)
{
    svam_ctx ctx;
    test_alloc ta;
    double V[15] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
    uint32_t T[8] = {0, 1, 2, 3, 1, 2, 3, 4};
    int32_t reg[2] = {1, 2};
    double u[5] = {0, 0.25, 0.5, 0.75, 1}, g[6] = {1, 0, 0, 0.1, 0.2, 0.3};
    svam_vtk_field pf = {"u", u, 1}, cf = {"grad_u", g, 3}, bad = {"has space", u, 1};
    svam_tetmesh m;
    char path[4096];
    size_t n;
    char *text;
    test_ctx_init(&ctx, &ta);
    memset(&m, 0, sizeof m);
    m.V = V;
    m.T = T;
    m.nv = 5;
    m.nt = 2;
    m.region = reg;
    path_in(path, sizeof path, fresh_tmpdir(), "tets.vtk");
    CHECK_STATUS(svam_io_write_vtk(&ctx, path, &m, &pf, 1, &cf, 1), SVAM_OK);
    text = (char *)slurp(path, &n);
    CHECK(text != NULL);
    if (text) {
        text = (char *)realloc(text, n + 1);
        text[n] = '\0';
        CHECK(strncmp(text, "# vtk DataFile Version 3.0\n", 27) == 0);
        CHECK(strstr(text, "\nPOINTS 5 double\n0 0 0\n1 0 0\n") != NULL);
        CHECK(strstr(text, "\nCELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\nCELL_TYPES 2\n10\n10\n"));
        CHECK(strstr(text, "\nPOINT_DATA 5\nSCALARS u double 1\nLOOKUP_TABLE default\n0\n"
                           "0.25\n0.5\n0.75\n1\n"));
        CHECK(strstr(text, "\nCELL_DATA 2\nSCALARS region int 1\nLOOKUP_TABLE default\n1\n2\n"
                           "VECTORS grad_u double\n1 0 0\n0.10000000000000001 "
                           "0.20000000000000001 0.29999999999999999\n"));
        free(text);
    }
    CHECK_STATUS(svam_io_write_vtk(&ctx, path, &m, &bad, 1, NULL, 0), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "point field 0: name") != NULL);
    cf.components = 2;
    CHECK_STATUS(svam_io_write_vtk(&ctx, path, &m, NULL, 0, &cf, 1), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "'grad_u': 2 components") != NULL);
    T[7] = 5;
    CHECK_STATUS(svam_io_write_vtk(&ctx, path, &m, NULL, 0, NULL, 0), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "tet 1 references vertex 5") != NULL);
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
}

/* ---- 3MF and PNG, re-read by independent readers ------------------------------------- */

static uint32_t rd16(const unsigned char *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }
static uint32_t rd32(const unsigned char *p) { return rd16(p) | rd16(p + 2) << 16; }
static uint32_t rd32be(const unsigned char *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Bit-at-a-time CRC-32: independent of the library's table-driven one. */
static uint32_t crc32_bitwise(uint32_t crc, const unsigned char *p, size_t n)
{
    size_t i;
    int k;
    crc = ~crc;
    for (i = 0; i < n; i++) {
        crc ^= p[i];
        for (k = 0; k < 8; k++)
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

/* Find a stored zip entry by name through the central directory, checking every
 * entry's local header, sizes and CRC. Returns its bytes (inside zip) or NULL. */
static const unsigned char *zip_entry(const unsigned char *zip, size_t n, const char *want,
                                      size_t *len, int *entries)
{
    const unsigned char *end = zip + n - 22, *cd, *found = NULL;
    uint32_t count, i;
    *entries = 0;
    if (n < 22 || rd32(end) != 0x06054b50u)
        return NULL;
    count = rd16(end + 10);
    cd = zip + rd32(end + 16);
    for (i = 0; i < count; i++) {
        uint32_t nl = rd16(cd + 28), size = rd32(cd + 24), off = rd32(cd + 42);
        const unsigned char *lh = zip + off, *data;
        if (rd32(cd) != 0x02014b50u || rd32(lh) != 0x04034b50u || rd16(cd + 10) != 0 ||
            rd32(cd + 20) != size || memcmp(lh + 30, cd + 46, nl) != 0 ||
            rd32(lh + 14) != rd32(cd + 16))
            return NULL;
        data = lh + 30 + nl + rd16(lh + 28);
        if (crc32_bitwise(0, data, size) != rd32(cd + 16))
            return NULL;
        if (strlen(want) == nl && memcmp(cd + 46, want, nl) == 0) {
            found = data;
            *len = size;
        }
        (*entries)++;
        cd += 46 + nl + rd16(cd + 30) + rd16(cd + 32);
    }
    return found;
}

static size_t count_substr(const unsigned char *p, size_t n, const char *sub)
{
    size_t k = strlen(sub), i, c = 0;
    for (i = 0; i + k <= n; i++)
        if (memcmp(p + i, sub, k) == 0)
            c++;
    return c;
}

static const uint32_t cube_T[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                    1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};

/* Axis cube [x0, x0+10] × [0,10] × [0,10] into V (24 doubles). */
static svam_mesh cube_at(double *V, double x0)
{
    svam_mesh m;
    int i;
    for (i = 0; i < 8; i++) {
        V[3 * i] = x0 + ((i == 1 || i == 2 || i == 5 || i == 6) ? 10 : 0);
        V[3 * i + 1] = (i == 2 || i == 3 || i == 6 || i == 7) ? 10 : 0;
        V[3 * i + 2] = i >= 4 ? 10 : 0;
    }
    m.V = V;
    m.T = (uint32_t *)cube_T;
    m.nv = 8;
    m.nt = 12;
    return m;
}

static void write_two_cubes_3mf(svam_ctx *ctx, const char *path, svam_status want)
{
    double V1[24], V2[24];
    svam_mesh a = cube_at(V1, 0), b = cube_at(V2, 10);
    svam_3mf_part p[2];
    p[0].mesh = &a;
    p[0].name = "material_1";
    p[0].extruder = 1;
    p[0].rgb = 0xE04020;
    p[1].mesh = &b;
    p[1].name = "material <2> & co";
    p[1].extruder = 2;
    p[1].rgb = 0x2040E0;
    CHECK_STATUS(svam_io_write_3mf(ctx, path, "circuit", p, 2), want);
}

TEST(io_3mf_is_one_object_with_two_parts_in_a_valid_stored_zip)
{
    svam_ctx ctx;
    test_alloc ta;
    char path[4096], path2[4096], cmd[8300];
    unsigned char *zip;
    const unsigned char *model, *config;
    size_t n, nm = 0, nc = 0;
    int entries;
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), "two.3mf");
    path_in(path2, sizeof path2, test_tmpdir(), "two_again.3mf");
    write_two_cubes_3mf(&ctx, path, SVAM_OK);
    write_two_cubes_3mf(&ctx, path2, SVAM_OK);
    CHECK(same_file_bytes(path, path2)); /* byte-reproducible */
    zip = slurp(path, &n);
    CHECK(zip != NULL);
    if (!zip)
        return;
    model = zip_entry(zip, n, "3D/3dmodel.model", &nm, &entries);
    config = zip_entry(zip, n, "Metadata/Slic3r_PE_model.config", &nc, &entries);
    CHECK(entries == 5);
    CHECK(zip_entry(zip, n, "[Content_Types].xml", &nc, &entries) != NULL);
    CHECK(zip_entry(zip, n, "_rels/.rels", &nc, &entries) != NULL);
    config = zip_entry(zip, n, "Metadata/Slic3r_PE_model.config", &nc, &entries);
    CHECK(model != NULL && config != NULL);
    if (model && config) {
        CHECK(count_substr(model, nm, "<object ") == 1);
        CHECK(count_substr(model, nm, "<vertex ") == 16);
        CHECK(count_substr(model, nm, "<triangle ") == 24);
        CHECK(count_substr(model, nm, "p1=\"1\"") == 12);
        CHECK(count_substr(model, nm, "<base ") == 2);
        CHECK(count_substr(model, nm, "displaycolor=\"#2040E0FF\"") == 1);
        CHECK(count_substr(model, nm, "transform=\"1 0 0 0 1 0 0 0 1 0 0 0\"") == 1);
        CHECK(count_substr(model, nm, "name=\"material &lt;2&gt; &amp; co\"") == 1);
        /* part 2's first triangle is offset by part 1's 8 vertices */
        CHECK(count_substr(model, nm, "<triangle v1=\"8\" v2=\"10\" v3=\"9\" pid=\"1\" p1=\"1\"/>") == 1);
        CHECK(count_substr(config, nc, "<volume firstid=\"0\" lastid=\"11\">") == 1);
        CHECK(count_substr(config, nc, "<volume firstid=\"12\" lastid=\"23\">") == 1);
        CHECK(count_substr(config, nc, "key=\"extruder\" value=\"1\"") == 1);
        CHECK(count_substr(config, nc, "key=\"extruder\" value=\"2\"") == 1);
        config = zip_entry(zip, n, "Metadata/Slic3r_PE.config", &nc, &entries);
        CHECK(config && count_substr(config, nc, "\n; nozzle_diameter = 0.4,0.4\n") == 1);
    }
    free(zip);
    if (system("unzip -v >/dev/null 2>&1") == 0) {
        snprintf(cmd, sizeof cmd, "unzip -tq '%s' >/dev/null 2>&1", path);
        CHECK(system(cmd) == 0);
    }
    /* A single mesh by extension: one part; reading 3MF back is refused clearly. */
    {
        svam_mesh o = octahedron(), m;
        path_in(path, sizeof path, test_tmpdir(), "one.3mf");
        CHECK_STATUS(svam_io_write_mesh(&ctx, path, &o, SVAM_FORMAT_AUTO), SVAM_OK);
        zip = slurp(path, &n);
        model = zip ? zip_entry(zip, n, "3D/3dmodel.model", &nm, &entries) : NULL;
        CHECK(model && count_substr(model, nm, "<vertex ") == 6 &&
              count_substr(model, nm, "<triangle ") == 8);
        free(zip);
        CHECK_STATUS(svam_io_read_mesh(&ctx, path, NULL, &m), SVAM_E_UNSUPPORTED);
        CHECK(strstr(ctx.message, "one.3mf") && strstr(ctx.message, "not supported"));
    }
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
}

/* PrusaSlicer (when installed) slices our 3MF, with no option of its own, as one object
 * of two parts printed by two extruders: its G-code changes tools between T0 and T1
 * (the package's project settings carry the two-extruder printer). */
TEST(io_3mf_prusaslicer_prints_the_parts_with_two_extruders)
{
    svam_ctx ctx;
    char path[4096], gcode[4096], info[4096], cmd[16800];
    unsigned char *g;
    size_t n;
    svam_ctx_init(&ctx);
    if (system("command -v prusa-slicer >/dev/null 2>&1") != 0) {
        fprintf(stderr, "prusa-slicer not installed: skipped\n");
        return;
    }
    path_in(path, sizeof path, fresh_tmpdir(), "two.3mf");
    path_in(gcode, sizeof gcode, test_tmpdir(), "two.gcode");
    path_in(info, sizeof info, test_tmpdir(), "two.info");
    write_two_cubes_3mf(&ctx, path, SVAM_OK);
    snprintf(cmd, sizeof cmd,
             "prusa-slicer --info '%s' >'%s' 2>/dev/null && prusa-slicer --export-gcode "
             "--output '%s' '%s' >/dev/null 2>&1",
             path, info, gcode, path);
    CHECK(system(cmd) == 0);
    g = slurp(info, &n);
    CHECK(g && count_substr(g, n, "number_of_parts =  2") == 1);
    CHECK(g && count_substr(g, n, "min_x = 0.000000") == 1 &&
          count_substr(g, n, "max_x = 20.000000") == 1); /* in place, not re-arranged */
    free(g);
    g = slurp(gcode, &n);
    CHECK(g != NULL);
    if (g) {
        CHECK(count_substr(g, n, "\nT0") > 0);
        CHECK(count_substr(g, n, "\nT1") > 0);
    }
    free(g);
}

TEST(io_3mf_refuses_empty_or_invalid_parts)
{
    svam_ctx ctx;
    test_alloc ta;
    double V[24];
    svam_mesh a = cube_at(V, 0), empty;
    svam_3mf_part p;
    char path[4096];
    test_ctx_init(&ctx, &ta);
    memset(&empty, 0, sizeof empty);
    path_in(path, sizeof path, fresh_tmpdir(), "bad.3mf");
    CHECK_STATUS(svam_io_write_3mf(&ctx, path, NULL, NULL, 0), SVAM_E_INVALID_ARG);
    memset(&p, 0, sizeof p);
    p.mesh = &empty;
    CHECK_STATUS(svam_io_write_3mf(&ctx, path, NULL, &p, 1), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "part 0 has no triangles") != NULL);
    V[5] = INFINITY;
    p.mesh = &a;
    CHECK_STATUS(svam_io_write_3mf(&ctx, path, NULL, &p, 1), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "non-finite") != NULL);
    CHECK(access(path, F_OK) != 0);
    CHECK_NO_LEAKS(&ta);
}

/* Adler-32 by its definition (RFC 1950 §9), independent of the library's. */
static uint32_t adler_ref(const unsigned char *p, size_t n)
{
    uint64_t a = 1, b = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        a = (a + p[i]) % 65521;
        b = (b + a) % 65521;
    }
    return (uint32_t)(b << 16 | a);
}

/* Decode our PNG: signature, chunk CRCs, IHDR, stored-deflate IDAT, Adler-32, filter 0.
 * Returns malloc'd RGB pixels or NULL on any defect. */
static unsigned char *png_decode(const unsigned char *d, size_t n, uint32_t *w, uint32_t *h)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char *z = NULL, *raw = NULL, *rgb = NULL;
    size_t zn = 0, pos = 8, rn = 0, i, k;
    int ended = 0;
    *w = *h = 0;
    if (n < 8 || memcmp(d, sig, 8) != 0)
        return NULL;
    while (pos + 12 <= n && !ended) {
        uint32_t len = rd32be(d + pos);
        const unsigned char *type = d + pos + 4, *data = d + pos + 8;
        if (pos + 12 + len > n || crc32_bitwise(0, type, 4 + (size_t)len) != rd32be(data + len))
            goto bad;
        if (memcmp(type, "IHDR", 4) == 0) {
            if (len != 13 || data[8] != 8 || data[9] != 2 || data[12] != 0)
                goto bad;
            *w = rd32be(data);
            *h = rd32be(data + 4);
        } else if (memcmp(type, "IDAT", 4) == 0) {
            z = (unsigned char *)realloc(z, zn + len + 1);
            memcpy(z + zn, data, len);
            zn += len;
        } else if (memcmp(type, "IEND", 4) == 0) {
            ended = 1;
        }
        pos += 12 + (size_t)len;
    }
    if (!ended || !z || zn < 6 || ((unsigned)z[0] << 8 | z[1]) % 31 != 0 || (z[0] & 0x0f) != 8)
        goto bad;
    raw = (unsigned char *)malloc(zn);
    for (k = 2;;) {
        uint32_t len, nlen;
        int final;
        if (k + 5 > zn || (z[k] & 6) != 0)
            goto bad;
        final = z[k] & 1;
        len = rd16(z + k + 1);
        nlen = rd16(z + k + 3);
        if ((len ^ 0xffffu) != nlen || k + 5 + len > zn)
            goto bad;
        memcpy(raw + rn, z + k + 5, len);
        rn += len;
        k += 5 + len;
        if (final)
            break;
    }
    if (k + 4 != zn || rd32be(z + k) != adler_ref(raw, rn) || rn != (size_t)*h * (3 * *w + 1))
        goto bad;
    rgb = (unsigned char *)malloc((size_t)*w * *h * 3);
    for (i = 0; i < *h; i++) {
        if (raw[i * (3 * *w + 1)] != 0)
            goto bad;
        memcpy(rgb + i * 3 * *w, raw + i * (3 * *w + 1) + 1, 3 * (size_t)*w);
    }
    free(z);
    free(raw);
    return rgb;
bad:
    free(z);
    free(raw);
    free(rgb);
    return NULL;
}

TEST(io_png_re_reads_with_valid_crcs_adler_and_identical_pixels)
{
    svam_ctx ctx;
    test_alloc ta;
    const uint32_t sizes[3][2] = {{1, 1}, {7, 3}, {301, 97}}; /* the last needs 2 blocks */
    int s;
    test_ctx_init(&ctx, &ta);
    for (s = 0; s < 3; s++) {
        uint32_t w = sizes[s][0], h = sizes[s][1], rw, rh;
        size_t i, n;
        unsigned char *img = (unsigned char *)malloc((size_t)w * h * 3), *file, *back;
        char path[4096];
        uint64_t seed = 77;
        for (i = 0; i < (size_t)w * h * 3; i++)
            img[i] = (unsigned char)(rng_next(&seed) & 0xff);
        path_in(path, sizeof path, s ? test_tmpdir() : fresh_tmpdir(), "img.png");
        CHECK_STATUS(svam_io_write_png(&ctx, path, w, h, img), SVAM_OK);
        file = slurp(path, &n);
        back = file ? png_decode(file, n, &rw, &rh) : NULL;
        CHECK_MSG(back != NULL, "%ux%u: not a valid PNG", (unsigned)w, (unsigned)h);
        if (back) {
            CHECK(rw == w && rh == h);
            CHECK(memcmp(back, img, (size_t)w * h * 3) == 0);
        }
        free(back);
        free(file);
        free(img);
    }
    CHECK_STATUS(svam_io_write_png(&ctx, "x.png", 0, 5, (const uint8_t *)"abc"), SVAM_E_INVALID_ARG);
    CHECK(leftovers(test_tmpdir()) == 0);
    CHECK_NO_LEAKS(&ta);
}

/* The exact fast path (short mantissas, small exponents) and strtod agree bit for bit on
 * the numbers typical exporters write, and on the boundary cases of that path. */
TEST(io_number_parser_matches_strtod_bit_for_bit)
{
    svam__text t;
    uint64_t seed = 123;
    size_t i, bad = 0;
    static const char *const fixed[] = {
        "0", "-0", "+0.000", "1e22", "1e23", "-1e-22", "123456789012345", "1234567890123456",
        "0.1", "9007199254740993", "4.9406564584124654e-324", "1.7976931348623157e308",
        "2.2250738585072011e-308", "000000000000000000001.5", "1.000000000000000000001",
        "123456789012345e-22", "123456789012345e7", ".5", "5.", "1E+0", "-7.25e-3"};
    svam__text_init(&t, "", 0, "n");
    for (i = 0; i < N_CASES(fixed) + 20000; i++) {
        char buf[64];
        const char *s = buf;
        double got = -1, want;
        int r;
        if (i < N_CASES(fixed)) {
            s = fixed[i];
        } else if (i % 2) {
            snprintf(buf, sizeof buf, "%.*e", (int)(rng_next(&seed) % 15),
                     rng_double(&seed) * 1000);
        } else {
            snprintf(buf, sizeof buf, "%llue%d",
                     (unsigned long long)(rng_next(&seed) % 1000000000000000ULL),
                     (int)(rng_next(&seed) % 61) - 30);
        }
        r = svam__parse_double(&t, s, strlen(s), &got);
        want = strtod(s, NULL);
        if (r != SVAM__NUM_OK || !same_double(got, want)) {
            if (bad++ < 5)
                fprintf(stderr, "%s: parsed %.17g, strtod %.17g\n", s, got, want);
        }
    }
    CHECK_MSG(bad == 0, "%zu numbers differ", bad);
    CHECK(svam__parse_double(&t, "1e999", 5, &(double){0}) == SVAM__NUM_NONFINITE);
    CHECK(svam__parse_double(&t, "0x10", 4, &(double){0}) == SVAM__NUM_SYNTAX);
    CHECK(svam__parse_double(&t, "1e", 2, &(double){0}) == SVAM__NUM_SYNTAX);
    CHECK(svam__parse_double(&t, "-.e1", 4, &(double){0}) == SVAM__NUM_SYNTAX);
    CHECK(svam__parse_double(&t, "NaN", 3, &(double){0}) == SVAM__NUM_NONFINITE);
}

static int cancel_reading(void *user, const char *stage, double fraction)
{
    int *calls = (int *)user;
    (*calls)++;
    return strcmp(stage, "read") == 0 && fraction > 0 && fraction < 1;
}

/* n copies of piece between head and tail, as one string (malloc'd). */
static char *repeat_text(const char *head, const char *piece, size_t n, const char *tail,
                         size_t *len)
{
    size_t hl = strlen(head), pl = strlen(piece), tl = strlen(tail), i;
    char *s = (char *)malloc(hl + pl * n + tl + 1);
    memcpy(s, head, hl);
    for (i = 0; i < n; i++)
        memcpy(s + hl + i * pl, piece, pl);
    memcpy(s + hl + n * pl, tail, tl + 1);
    *len = hl + pl * n + tl;
    return s;
}

TEST(io_readers_report_progress_and_stop_when_cancelled)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m, w = random_mesh(1000, 66000, 1, 8);
    char path[4096];
    unsigned char *data[3];
    size_t len[3];
    const char *names[3] = {"c.stl", "c_ascii.stl", "c.obj"};
    int i, calls;
    test_ctx_init(&ctx, &ta);
    path_in(path, sizeof path, fresh_tmpdir(), names[0]);
    CHECK_STATUS(svam_io_write_mesh(&ctx, path, &w, SVAM_FORMAT_STL_BINARY), SVAM_OK);
    data[0] = slurp(path, &len[0]);
    data[1] = (unsigned char *)repeat_text(
        "solid s\n",
        "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\n"
        "endfacet\n",
        66000, "endsolid s\n", &len[1]);
    data[2] = (unsigned char *)repeat_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "f 1 2 3\n", 66000,
                                           "", &len[2]);
    for (i = 0; i < 3; i++) {
        calls = 0;
        ctx.progress = cancel_reading;
        ctx.progress_user = &calls;
        CHECK_STATUS(svam_io_read_mesh_memory(&ctx, data[i], len[i], names[i], SVAM_FORMAT_AUTO,
                                              NULL, &m),
                     SVAM_E_CANCELLED);
        CHECK(calls == 1 && mesh_is_zeroed(&m));
        CHECK(strstr(ctx.message, "cancelled") != NULL);
        ctx.progress = NULL;
        CHECK_STATUS(svam_io_read_mesh_memory(&ctx, data[i], len[i], names[i], SVAM_FORMAT_AUTO,
                                              NULL, &m),
                     SVAM_OK);
        CHECK(m.nt == 66000);
        svam_mesh_free(&ctx, &m);
        free(data[i]);
    }
    CHECK_NO_LEAKS(&ta);
    free(w.V);
    free(w.T);
}

static size_t count_digit_comma_digit(const unsigned char *p, size_t n)
{
    size_t i, c = 0;
    for (i = 1; i + 1 < n; i++)
        c += p[i] == ',' && p[i - 1] >= '0' && p[i - 1] <= '9' && p[i + 1] >= '0' &&
             p[i + 1] <= '9';
    return c;
}

/* Under a locale whose decimal point is ',' (compiled with localedef when the machine
 * has the sources), files are still written and read with '.'. */
TEST(io_numbers_ignore_a_comma_decimal_locale)
{
    svam_ctx ctx;
    test_alloc ta;
    char locdir[4096], cmd[8400], path[4096];
    svam_mesh w = random_mesh(50, 80, 0, 21), m;
    struct stat st;
    const char *fmt_names[2] = {"comma.obj", "comma_ascii.stl"};
    const svam_mesh_format fmts[2] = {SVAM_FORMAT_OBJ, SVAM_FORMAT_STL_ASCII};
    int i;
    test_ctx_init(&ctx, &ta);
    path_in(locdir, sizeof locdir, test_tmpdir(), "locales");
    path_in(path, sizeof path, locdir, "de_DE.UTF-8");
    if (stat(path, &st) != 0) {
        mkdir(locdir, 0755);
        snprintf(cmd, sizeof cmd, "localedef -i de_DE -f UTF-8 '%s' >/dev/null 2>&1", path);
        (void)system(cmd);
    }
    setenv("LOCPATH", locdir, 1);
    if (!setlocale(LC_NUMERIC, "de_DE.UTF-8")) {
        fprintf(stderr, "no de_DE locale could be made here: skipped\n");
        unsetenv("LOCPATH");
        free(w.V);
        free(w.T);
        return;
    }
    {
        char probe[16];
        snprintf(probe, sizeof probe, "%.1f", 0.5);
        CHECK(strcmp(probe, "0,5") == 0); /* the locale really is in effect */
    }
    for (i = 0; i < 2; i++) {
        size_t n, k, bad = 0;
        unsigned char *text;
        path_in(path, sizeof path, test_tmpdir(), fmt_names[i]);
        CHECK_STATUS(svam_io_write_mesh(&ctx, path, &w, fmts[i]), SVAM_OK);
        text = slurp(path, &n);
        CHECK(text && count_digit_comma_digit(text, n) == 0 && memchr(text, '.', n) != NULL);
        free(text);
        CHECK_STATUS(svam_io_read_mesh(&ctx, path, NULL, &m), SVAM_OK);
        if (i == 0 && m.nv == w.nv)
            for (k = 0; k < 3 * w.nv; k++)
                bad += !same_double(m.V[k], w.V[k]);
        CHECK(m.nt == w.nt && bad == 0);
        svam_mesh_free(&ctx, &m);
    }
    setlocale(LC_NUMERIC, "C");
    unsetenv("LOCPATH");
    CHECK_NO_LEAKS(&ta);
    free(w.V);
    free(w.T);
}

static const test_case cases[] = {
    T(io_hostile_files_fail_with_status_file_place_and_defect),
    T(io_hostile_buffers_fail_the_same_from_memory),
    T(io_missing_file_and_directory_are_io_errors),
    T(io_ascii_stl_multiple_solids_concatenate_unwelded),
    T(io_ascii_stl_accepts_any_whitespace_case_and_crlf),
    T(io_binary_stl_starting_with_solid_is_read_as_binary),
    T(io_obj_accepts_every_corner_form_and_negative_indices),
    T(io_obj_polygons_are_fan_split_from_the_first_corner),
    T(io_obj_comments_crlf_and_line_continuations),
    T(io_format_is_detected_from_content_without_extension),
    T(io_larger_than_limits_gives_limit_status),
    T(io_megabyte_lines_are_read_or_refused_without_choking),
    T(io_binary_stl_round_trip_keeps_float_coordinates_exactly),
    T(io_ascii_stl_round_trip_keeps_double_coordinates_exactly),
    T(io_obj_round_trip_keeps_coordinates_and_indexing_exactly),
    T(io_binary_stl_has_unit_right_hand_normals_and_no_solid_header),
    T(io_writers_give_identical_bytes_every_time),
    T(io_writers_refuse_invalid_meshes_and_write_nothing),
    T(io_every_reader_survives_failure_of_every_allocation),
    T(io_every_writer_survives_failure_of_every_allocation),
    T(io_failure_midway_keeps_the_earlier_file_byte_identical),
    T(io_transaction_replaces_all_files_or_none),
    T(io_write_to_dev_full_fails_cleanly),
    T(io_write_into_missing_or_unwritable_directory_fails_cleanly),
    T(io_overwrite_keeps_the_earlier_file_mode),
    T(io_vtk_writes_points_tets_and_named_fields),
    T(io_3mf_is_one_object_with_two_parts_in_a_valid_stored_zip),
    T(io_3mf_prusaslicer_prints_the_parts_with_two_extruders),
    T(io_3mf_refuses_empty_or_invalid_parts),
    T(io_png_re_reads_with_valid_crcs_adler_and_identical_pixels),
    T(io_number_parser_matches_strtod_bit_for_bit),
    T(io_readers_report_progress_and_stop_when_cancelled),
    T(io_numbers_ignore_a_comma_decimal_locale),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
