/* io/obj_read.c — Wavefront OBJ reader: v and f statements, polygons fan-split, relative
 * (negative) indices; other statements accepted and ignored.
 * Based on: the Wavefront Advanced Visualizer OBJ specification (Appendix B1, version
 * 3.0): vertex references v, v/vt, v//vn, v/vt/vn; negative indices count back from the
 * most recent vertex; '\' at the end of a line continues it. */
#include "internal.h"
#include <stdint.h>
#include <stdio.h>

typedef struct obj_parser {
    svam_ctx *ctx;
    svam__text s;
    const svam__read_limits *lim;
    svam__vec V;     /* doubles, 3 per vertex */
    svam__vec T;     /* uint32, 3 per triangle */
    svam__vec poly;  /* uint32 corners of the face being read */
    size_t nvt, nvn; /* texture / normal vertices seen so far */
    const char *tok;
    size_t len;
    unsigned long tok_line;
} obj_parser;

/* Statements that carry nothing a triangle mesh needs. */
static const char *const ignored[] = {
    "vt", "vn", "vp", "g", "o", "s", "usemtl", "mtllib", "l", "p", "lod", "maplib", "usemap",
    "shadow_obj", "trace_obj", "bevel", "c_interp", "d_interp", "cstype", "deg", "bmat",
    "step", "curv", "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con",
    "ctech", "stech", "mg"};

/* Is the text at p a line continuation ('\' then LF or CRLF)? Returns its length. */
static size_t continuation(const char *p, const char *end)
{
    if (p < end && *p == '\\') {
        if (p + 1 < end && p[1] == '\n')
            return 2;
        if (p + 2 < end && p[1] == '\r' && p[2] == '\n')
            return 3;
    }
    return 0;
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

/* Next token of the current statement; len 0 at its end ('\n', '#', end of file). */
static void next_token(obj_parser *P)
{
    svam__text *s = &P->s;
    for (;;) {
        size_t c;
        while (s->p < s->end && is_space(*s->p))
            s->p++;
        c = continuation(s->p, s->end);
        if (!c)
            break;
        s->p += c;
        s->line++;
    }
    P->tok = s->p;
    P->tok_line = s->line;
    while (s->p < s->end && !is_space(*s->p) && *s->p != '\n' && *s->p != '#' &&
           !continuation(s->p, s->end))
        s->p++;
    P->len = (size_t)(s->p - P->tok);
}

/* Skip the rest of the statement, its comment and the newline. */
static void end_statement(obj_parser *P)
{
    svam__text *s = &P->s;
    while (s->p < s->end && *s->p != '\n') {
        size_t c = *s->p == '#' ? 0 : continuation(s->p, s->end);
        if (c) {
            s->p += c;
            s->line++;
        } else {
            s->p++;
        }
    }
    if (s->p < s->end) {
        s->p++;
        s->line++;
    }
}

static svam_status vertex(obj_parser *P)
{
    double x[3], extra;
    int k;
    char shown[40];
    for (k = 0;; k++) {
        int r;
        next_token(P);
        if (P->len == 0)
            break;
        r = svam__parse_double(&P->s, P->tok, P->len, k < 3 ? &x[k] : &extra);
        if (r == SVAM__NUM_OK)
            continue;
        svam__token_show(P->tok, P->len, shown);
        if (r == SVAM__NUM_NONFINITE)
            return svam__fail(P->ctx, SVAM_E_PARSE,
                              "%s: line %lu: vertex %zu: coordinate '%s' is not a finite number "
                              "(NaN/Inf)",
                              P->s.name, P->tok_line, P->V.len / 3 + 1, shown);
        if (r == SVAM__NUM_TOO_LONG)
            return svam__fail(P->ctx, SVAM_E_PARSE,
                              "%s: line %lu: number too long (%zu characters)", P->s.name,
                              P->tok_line, P->len);
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: expected a number, found '%s'",
                          P->s.name, P->tok_line, shown);
    }
    if (k < 3)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line %lu: vertex with %d coordinates (needs 3)", P->s.name,
                          P->tok_line, k);
    if (P->V.len / 3 >= P->lim->max_vertices)
        return svam__fail(P->ctx, SVAM_E_LIMIT,
                          "%s: line %lu: more than %zu vertices (the max_vertices limit)",
                          P->s.name, P->tok_line, P->lim->max_vertices);
    return svam__vec_push(P->ctx, &P->V, x, 3);
}

/* Parse an optionally signed integer at *p; 0 if there is none. Saturates far beyond
 * any valid index so that huge values are reported as out of range. */
static int parse_int(const char **p, const char *end, long long *out)
{
    const char *q = *p;
    long long v = 0;
    int neg = 0, digits = 0;
    if (q < end && (*q == '-' || *q == '+'))
        neg = *q++ == '-';
    while (q < end && *q >= '0' && *q <= '9') {
        if (v < 100000000000LL)
            v = v * 10 + (*q - '0');
        q++;
        digits = 1;
    }
    if (!digits)
        return 0;
    *out = neg ? -v : v;
    *p = q;
    return 1;
}

/* Resolve a 1-based or negative OBJ index against the n elements defined so far. */
static svam_status resolve(obj_parser *P, long long i, size_t n, const char *what, size_t *out)
{
    if (i == 0)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line %lu: %s index 0 is invalid (OBJ indices start at 1)",
                          P->s.name, P->tok_line, what);
    if (i > 0 && (unsigned long long)i <= n) {
        *out = (size_t)(i - 1);
        return SVAM_OK;
    }
    if (i < 0 && (unsigned long long)-i <= n) {
        *out = n - (size_t)-i;
        return SVAM_OK;
    }
    return svam__fail(P->ctx, SVAM_E_PARSE,
                      "%s: line %lu: %s index %lld out of range (%zu defined so far)", P->s.name,
                      P->tok_line, what, i, n);
}

/* One corner "v", "v/vt", "v//vn" or "v/vt/vn". */
static svam_status corner(obj_parser *P, uint32_t *vi)
{
    const char *p = P->tok, *end = P->tok + P->len;
    long long v, t, n;
    size_t r = 0;
    char shown[40];
    svam_status s;
    if (!parse_int(&p, end, &v))
        goto syntax;
    if ((s = resolve(P, v, P->V.len / 3, "vertex", &r)))
        return s;
    *vi = (uint32_t)r;
    if (p == end)
        return SVAM_OK;
    if (*p++ != '/' || p == end)
        goto syntax;
    if (*p != '/') {
        if (!parse_int(&p, end, &t))
            goto syntax;
        if ((s = resolve(P, t, P->nvt, "texture", &r)))
            return s;
        if (p == end)
            return SVAM_OK;
    }
    if (*p++ != '/' || !parse_int(&p, end, &n) || p != end)
        goto syntax;
    return resolve(P, n, P->nvn, "normal", &r);
syntax:
    svam__token_show(P->tok, P->len, shown);
    return svam__fail(P->ctx, SVAM_E_PARSE,
                      "%s: line %lu: bad face corner '%s' (expected v, v/vt, v//vn or v/vt/vn)",
                      P->s.name, P->tok_line, shown);
}

static svam_status face(obj_parser *P)
{
    const uint32_t *c;
    unsigned long line = P->tok_line;
    size_t k, n;
    svam_status s;
    P->poly.len = 0;
    for (;;) {
        uint32_t vi;
        next_token(P);
        if (P->len == 0)
            break;
        if ((s = corner(P, &vi)) || (s = svam__vec_push(P->ctx, &P->poly, &vi, 1)))
            return s;
    }
    n = P->poly.len;
    if (n < 3)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line %lu: face with %zu vertices (needs at least 3)", P->s.name,
                          line, n);
    if (P->T.len / 3 + (n - 2) > P->lim->max_triangles)
        return svam__fail(P->ctx, SVAM_E_LIMIT,
                          "%s: line %lu: more than %zu triangles (the max_triangles limit)",
                          P->s.name, line, P->lim->max_triangles);
    if ((s = svam__vec_reserve(P->ctx, &P->T, P->T.len + 3 * (n - 2))))
        return s;
    c = (const uint32_t *)P->poly.data;
    for (k = 1; k + 1 < n; k++) {
        uint32_t tri[3];
        tri[0] = c[0];
        tri[1] = c[k];
        tri[2] = c[k + 1];
        svam__vec_push(P->ctx, &P->T, tri, 3); /* cannot fail: reserved */
    }
    return SVAM_OK;
}

static svam_status statement(obj_parser *P)
{
    char shown[40];
    size_t k;
    next_token(P);
    if (P->len == 0)
        return SVAM_OK; /* blank line or comment */
    if (svam__token_is(P->tok, P->len, "v"))
        return vertex(P);
    if (svam__token_is(P->tok, P->len, "f") || svam__token_is(P->tok, P->len, "fo"))
        return face(P);
    if (svam__token_is(P->tok, P->len, "vt"))
        P->nvt++;
    if (svam__token_is(P->tok, P->len, "vn"))
        P->nvn++;
    for (k = 0; k < sizeof ignored / sizeof ignored[0]; k++)
        if (svam__token_is(P->tok, P->len, ignored[k]))
            return SVAM_OK;
    svam__token_show(P->tok, P->len, shown);
    return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: unknown OBJ statement '%s'",
                      P->s.name, P->tok_line, shown);
}

svam_status svam__read_obj(svam_ctx *ctx, const char *data, size_t size, const char *name,
                           const svam__read_limits *lim, svam_mesh *out)
{
    obj_parser P;
    svam_status s = SVAM_OK;
    memset(&P, 0, sizeof P);
    P.ctx = ctx;
    P.lim = lim;
    svam__text_init(&P.s, data, size, name);
    svam__vec_init(&P.V, sizeof(double));
    svam__vec_init(&P.T, sizeof(uint32_t));
    svam__vec_init(&P.poly, sizeof(uint32_t));
    while (P.s.p < P.s.end) {
        if ((P.s.line & SVAM__PROGRESS_EVERY) == SVAM__PROGRESS_EVERY &&
            (s = svam__progress(ctx, "read", (double)(P.s.p - data) / (double)(size + 1))))
            break;
        if ((s = statement(&P)))
            break;
        end_statement(&P);
    }
    svam__vec_free(ctx, &P.poly);
    if (!s && P.T.len == 0)
        s = svam__fail(ctx, SVAM_E_PARSE, "%s: OBJ with no faces (%zu vertices)", name,
                       P.V.len / 3);
    if (s) {
        svam__vec_free(ctx, &P.V);
        svam__vec_free(ctx, &P.T);
        return s;
    }
    out->nv = P.V.len / 3;
    out->nt = P.T.len / 3;
    out->V = (double *)svam__shrink(ctx, &P.V);
    out->T = (uint32_t *)svam__shrink(ctx, &P.T);
    return SVAM_OK;
}
