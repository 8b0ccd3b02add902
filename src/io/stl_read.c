/* io/stl_read.c — binary and ASCII STL readers (triangle soups, not welded).
 * Based on: the STL format of 3D Systems' StereoLithography Interface Specification
 * (1989): binary = 80-byte header, uint32 LE count, 50 bytes per facet (normal, three
 * vertices as float32 LE, uint16 attribute); ASCII = solid / facet normal / outer loop /
 * vertex ×3 / endloop / endfacet / endsolid. */
#include "internal.h"
#include <math.h>
#include <stdint.h>
#include <stdio.h>

static float le_float(const unsigned char *p)
{
    uint32_t u = (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
                 (uint32_t)p[3] << 24;
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

svam_status svam__read_stl_binary(svam_ctx *ctx, const unsigned char *data, size_t size,
                                  const char *name, const svam__read_limits *lim,
                                  svam_mesh *out)
{
    size_t nt = (size - 84) / 50, t;
    double *V;
    (void)size;
    if (nt == 0)
        return svam__fail(ctx, SVAM_E_PARSE, "%s: binary STL with no triangles", name);
    if (nt > lim->max_triangles)
        return svam__fail(ctx, SVAM_E_LIMIT,
                          "%s: %zu triangles exceeds the limit of %zu (max_triangles)", name, nt,
                          lim->max_triangles);
    V = (double *)svam__malloc_array(ctx, nt * 9, sizeof *V);
    if (!V)
        return svam__nomem(ctx, "STL vertices");
    for (t = 0; t < nt; t++) {
        const unsigned char *f = data + 84 + 50 * t + 12; /* skip the normal */
        int k;
        if ((t & SVAM__PROGRESS_EVERY) == SVAM__PROGRESS_EVERY &&
            svam__progress(ctx, "read", (double)t / (double)nt)) {
            svam__free(ctx, V);
            return SVAM_E_CANCELLED;
        }
        for (k = 0; k < 9; k++) {
            double x = (double)le_float(f + 4 * k);
            if (!isfinite(x)) {
                svam__free(ctx, V);
                return svam__fail(ctx, SVAM_E_PARSE,
                                  "%s: triangle %zu: vertex %d has a non-finite coordinate (%s)",
                                  name, t, k / 3, isnan(x) ? "NaN" : "Inf");
            }
            V[9 * t + (size_t)k] = x;
        }
    }
    return svam__mesh_from_soup(ctx, V, nt, out);
}

/* ---- ASCII ---------------------------------------------------------------------------- */

typedef struct stl_parser {
    svam_ctx *ctx;
    svam__text s;
    const svam__read_limits *lim;
    svam__vec V; /* doubles, 9 per triangle */
    const char *tok;
    size_t len;
    unsigned long tok_line;
    const char *start;
} stl_parser;

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/* Next whitespace-separated token (across lines); len 0 at the end of the file. */
static void next_token(stl_parser *P)
{
    svam__text *s = &P->s;
    while (s->p < s->end && is_blank(*s->p)) {
        if (*s->p == '\n')
            s->line++;
        s->p++;
    }
    P->tok = s->p;
    P->tok_line = s->line;
    while (s->p < s->end && !is_blank(*s->p))
        s->p++;
    P->len = (size_t)(s->p - P->tok);
}

static void skip_rest_of_line(stl_parser *P)
{
    svam__text *s = &P->s;
    while (s->p < s->end && *s->p != '\n')
        s->p++;
}

static svam_status unexpected(stl_parser *P, const char *wanted)
{
    char shown[40];
    if (P->len == 0)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line %lu: unexpected end of file, expected %s", P->s.name,
                          P->tok_line, wanted);
    svam__token_show(P->tok, P->len, shown);
    return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: expected %s, found '%s'", P->s.name,
                      P->tok_line, wanted, shown);
}

static svam_status expect(stl_parser *P, const char *kw)
{
    char wanted[32];
    next_token(P);
    if (svam__token_is(P->tok, P->len, kw))
        return SVAM_OK;
    snprintf(wanted, sizeof wanted, "'%s'", kw);
    return unexpected(P, wanted);
}

/* A coordinate (finite required) or a normal component (ignored, NaN tolerated since
 * exporters write "nan" normals for degenerate facets). */
static svam_status number(stl_parser *P, double *x, int is_normal, size_t tri)
{
    char shown[40];
    int r;
    next_token(P);
    if (P->len == 0)
        return unexpected(P, "a number");
    r = svam__parse_double(&P->s, P->tok, P->len, x);
    if (r == SVAM__NUM_OK || (is_normal && r == SVAM__NUM_NONFINITE))
        return SVAM_OK;
    svam__token_show(P->tok, P->len, shown);
    if (r == SVAM__NUM_NONFINITE)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line %lu: triangle %zu: vertex coordinate '%s' is not a finite "
                          "number (NaN/Inf)",
                          P->s.name, P->tok_line, tri, shown);
    if (r == SVAM__NUM_TOO_LONG)
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: number too long (%zu characters)",
                          P->s.name, P->tok_line, P->len);
    return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: expected a number, found '%s'",
                      P->s.name, P->tok_line, shown);
}

static svam_status facet(stl_parser *P)
{
    size_t tri = P->V.len / 9;
    double v[9];
    svam_status s;
    int k;
    if ((s = expect(P, "normal")))
        return s;
    for (k = 0; k < 3; k++)
        if ((s = number(P, NULL, 1, tri)))
            return s;
    if ((s = expect(P, "outer")) || (s = expect(P, "loop")))
        return s;
    for (k = 0; k < 9; k++) {
        if (k % 3 == 0 && (s = expect(P, "vertex")))
            return s;
        if ((s = number(P, &v[k], 0, tri)))
            return s;
    }
    if ((s = expect(P, "endloop")) || (s = expect(P, "endfacet")))
        return s;
    if (tri >= P->lim->max_triangles)
        return svam__fail(P->ctx, SVAM_E_LIMIT,
                          "%s: line %lu: more than %zu triangles (the max_triangles limit)",
                          P->s.name, P->tok_line, P->lim->max_triangles);
    return svam__vec_push(P->ctx, &P->V, v, 9);
}

static svam_status solid(stl_parser *P)
{
    unsigned long start = P->tok_line;
    skip_rest_of_line(P); /* the solid's name */
    for (;;) {
        svam_status s;
        next_token(P);
        if (svam__token_is(P->tok, P->len, "endsolid")) {
            skip_rest_of_line(P);
            return SVAM_OK;
        }
        if (P->len == 0)
            return svam__fail(P->ctx, SVAM_E_PARSE,
                              "%s: line %lu: unexpected end of file in the solid started at "
                              "line %lu (missing 'endsolid')",
                              P->s.name, P->tok_line, start);
        if (!svam__token_is(P->tok, P->len, "facet"))
            return unexpected(P, "'facet' or 'endsolid'");
        if ((P->V.len / 9 & SVAM__PROGRESS_EVERY) == SVAM__PROGRESS_EVERY &&
            (s = svam__progress(P->ctx, "read",
                                (double)(P->s.p - P->start) / (double)(P->s.end - P->start + 1))))
            return s;
        if ((s = facet(P)))
            return s;
    }
}

svam_status svam__read_stl_ascii(svam_ctx *ctx, const char *data, size_t size,
                                 const char *name, const svam__read_limits *lim, svam_mesh *out)
{
    stl_parser P;
    svam_status s = SVAM_OK;
    size_t nt;
    memset(&P, 0, sizeof P);
    P.ctx = ctx;
    P.lim = lim;
    svam__text_init(&P.s, data, size, name);
    P.start = data;
    svam__vec_init(&P.V, sizeof(double));
    for (;;) {
        next_token(&P);
        if (P.len == 0)
            break;
        if (!svam__token_is(P.tok, P.len, "solid")) {
            s = unexpected(&P, "'solid'");
            break;
        }
        if ((s = solid(&P)))
            break;
    }
    if (s) {
        svam__vec_free(ctx, &P.V);
        return s;
    }
    nt = P.V.len / 9;
    if (nt == 0) {
        svam__vec_free(ctx, &P.V);
        return svam__fail(ctx, SVAM_E_PARSE, "%s: ASCII STL with no triangles", name);
    }
    return svam__mesh_from_soup(ctx, (double *)svam__shrink(ctx, &P.V), nt, out);
}
