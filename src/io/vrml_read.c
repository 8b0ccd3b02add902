/* io/vrml_read.c — VRML 2.0 reader: the IndexedFaceSet surfaces of a scene graph of
 * Transform / Group / Shape nodes with DEF / USE, as a triangle soup in file units.
 * Based on: ISO/IEC 14772-1:1997 (VRML97): the file header, the lexical rules (commas are
 * white space, '#' comments), the node / field syntax, the Transform composition
 * T·C·R·SR·S·(-SR)·(-C), and IndexedFaceSet's coordIndex with -1 separators, ccw and
 * convex fields. */
#include "internal.h"
#include <math.h>
#include <stdint.h>
#include <stdio.h>

/* Limits that keep a hostile file from exhausting the stack or the clock: nodes nested
 * (through USE too) more deeply, or a graph expanding into more node visits, are refused. */
#define VRML_MAX_DEPTH 100
#define VRML_MAX_VISITS ((uint64_t)1 << 24)
#define NONE UINT32_MAX

enum tok_kind { TK_END, TK_WORD, TK_STRING, TK_LBRACE, TK_RBRACE, TK_LBRACKET, TK_RBRACKET };

typedef struct vrml_tok {
    int kind;
    const char *p;
    size_t len;
    unsigned long line;
} vrml_tok;

enum node_kind { NK_OTHER, NK_GROUP, NK_TRANSFORM, NK_SWITCH, NK_SHAPE, NK_FACESET, NK_COORD };

typedef struct vrml_node {
    int kind;
    unsigned long line;
    double m[12];        /* NK_TRANSFORM: row-major 3×4 affine map to the parent */
    uint32_t kids;       /* NK_GROUP / NK_TRANSFORM: head of the child list (links), or NONE */
    uint32_t ref;        /* NK_SHAPE: geometry node; NK_FACESET: coord node; or NONE */
    size_t first, count; /* NK_COORD: points [first, first+count) of pts (3 doubles each);
                            NK_FACESET: entries [first, first+count) of idx */
    size_t poly_first, poly_count; /* NK_FACESET: its polygons' records in polys */
    int ccw, convex;
    int32_t which;       /* NK_SWITCH: the chosen child (whichChoice), -1 = none */
    uint64_t tris, visits; /* triangles and node visits of one instance (saturated) */
    int height;            /* longest chain of nodes below and including this one */
} vrml_node;

typedef struct vrml_link {
    uint32_t node, next;
} vrml_link;

typedef struct vrml_def {
    const char *name;
    size_t len;
    uint32_t node;
} vrml_def;

typedef struct vrml_poly {
    size_t start;        /* first entry in idx */
    size_t n;            /* corners */
    unsigned long line;  /* where its first corner is */
} vrml_poly;

typedef struct vrml_parser {
    svam_ctx *ctx;
    svam__text s;
    const svam__read_limits *lim;
    size_t size;
    vrml_tok tok;           /* current token */
    svam__vec nodes;        /* vrml_node */
    svam__vec links;        /* vrml_link: child lists */
    svam__vec pts;          /* double, 3 per point of every Coordinate */
    svam__vec idx;          /* int32 coordIndex entries of every IndexedFaceSet */
    svam__vec polys;        /* vrml_poly */
    svam__vec defs;         /* vrml_def */
    svam__vec out;          /* double, 9 per triangle */
    int depth;
    unsigned long next_progress;
} vrml_parser;

#define NODE(P, i) (&SVAM__VEC_AT(&(P)->nodes, vrml_node, i))

static uint64_t sat_add(uint64_t a, uint64_t b) { return a + b < a ? UINT64_MAX : a + b; }

/* ---- lexer --------------------------------------------------------------------------- */

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ',' || c == '\f' ||
           c == '\v';
}

static int is_delim(char c)
{
    return is_blank(c) || c == '#' || c == '{' || c == '}' || c == '[' || c == ']' || c == '"';
}

static svam_status lex(vrml_parser *P)
{
    svam__text *s = &P->s;
    vrml_tok *t = &P->tok;
    for (;;) {
        while (s->p < s->end && is_blank(*s->p))
            if (*s->p++ == '\n')
                s->line++;
        if (s->p < s->end && *s->p == '#') {
            while (s->p < s->end && *s->p != '\n')
                s->p++;
            continue;
        }
        break;
    }
    t->p = s->p;
    t->line = s->line;
    t->len = 0;
    if (s->p >= s->end) {
        t->kind = TK_END;
        return SVAM_OK;
    }
    switch (*s->p) {
    case '{': t->kind = TK_LBRACE; break;
    case '}': t->kind = TK_RBRACE; break;
    case '[': t->kind = TK_LBRACKET; break;
    case ']': t->kind = TK_RBRACKET; break;
    case '"':
        t->kind = TK_STRING;
        for (s->p++; s->p < s->end && *s->p != '"'; s->p++) {
            if (*s->p == '\\' && s->p + 1 < s->end)
                s->p++;
            if (*s->p == '\n')
                s->line++;
        }
        if (s->p >= s->end)
            return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: string never closed", s->name,
                              t->line);
        s->p++;
        t->len = (size_t)(s->p - t->p);
        return SVAM_OK;
    default:
        t->kind = TK_WORD;
        while (s->p < s->end && !is_delim(*s->p))
            s->p++;
        t->len = (size_t)(s->p - t->p);
        return SVAM_OK;
    }
    s->p++;
    t->len = 1;
    return SVAM_OK;
}

/* The token after the current one, without consuming anything. */
static svam_status peek(vrml_parser *P, vrml_tok *out)
{
    svam__text saved = P->s;
    vrml_tok cur = P->tok;
    svam_status st = lex(P);
    *out = P->tok;
    P->s = saved;
    P->tok = cur;
    return st;
}

static int word_is(const vrml_tok *t, const char *w)
{
    return t->kind == TK_WORD && t->len == strlen(w) && memcmp(t->p, w, t->len) == 0;
}

static int is_number_start(const vrml_tok *t)
{
    char c = t->len ? t->p[0] : 0;
    return t->kind == TK_WORD && ((c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.');
}

static svam_status expected(vrml_parser *P, const char *what)
{
    char shown[40];
    if (P->tok.kind == TK_END)
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: expected %s, found the end of "
                          "the file", P->s.name, P->tok.line, what);
    svam__token_show(P->tok.p, P->tok.len, shown);
    return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: expected %s, found '%s'", P->s.name,
                      P->tok.line, what, shown);
}

static svam_status progress(vrml_parser *P)
{
    if (P->s.line < P->next_progress)
        return SVAM_OK;
    P->next_progress = P->s.line + SVAM__PROGRESS_EVERY;
    return svam__progress(P->ctx, "read",
                          (double)(P->s.p - (P->s.end - P->size)) / (double)(P->size + 1));
}

/* ---- values ------------------------------------------------------------------------ */

/* The current token as a finite double; consumes it. */
static svam_status number(vrml_parser *P, const char *field, double *out)
{
    char shown[40];
    int r = P->tok.kind == TK_WORD ? svam__parse_double(&P->s, P->tok.p, P->tok.len, out)
                                   : SVAM__NUM_SYNTAX; /* never an empty token */
    if (P->tok.kind == TK_WORD && r == SVAM__NUM_OK)
        return lex(P);
    svam__token_show(P->tok.p, P->tok.len, shown);
    if (P->tok.kind == TK_WORD && r == SVAM__NUM_NONFINITE)
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: %s: '%s' is not a finite number",
                          P->s.name, P->tok.line, field, shown);
    return expected(P, "a number");
}

/* The current token as a 32-bit decimal integer; consumes it. */
static svam_status integer(vrml_parser *P, int32_t *out)
{
    const char *p = P->tok.p, *end = P->tok.p + P->tok.len;
    int neg = 0;
    long long v = 0;
    if (P->tok.kind != TK_WORD || p == end)
        return expected(P, "an integer");
    if (*p == '-' || *p == '+')
        neg = *p++ == '-';
    if (p == end)
        return expected(P, "an integer");
    for (; p < end; p++) {
        if (*p < '0' || *p > '9')
            return expected(P, "an integer");
        if (v <= (long long)INT32_MAX + 1)
            v = v * 10 + (*p - '0');
    }
    if (neg)
        v = -v;
    if (v > INT32_MAX || v < INT32_MIN) {
        char shown[40];
        svam__token_show(P->tok.p, P->tok.len, shown);
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: integer '%s' out of 32-bit range",
                          P->s.name, P->tok.line, shown);
    }
    *out = (int32_t)v;
    return lex(P);
}

static svam_status numbers(vrml_parser *P, const char *field, double *v, int n)
{
    int k;
    svam_status st;
    for (k = 0; k < n; k++)
        if ((st = number(P, field, &v[k])))
            return st;
    return SVAM_OK;
}

static svam_status boolean(vrml_parser *P, int *out)
{
    if (word_is(&P->tok, "TRUE") || word_is(&P->tok, "FALSE")) {
        *out = P->tok.p[0] == 'T';
        return lex(P);
    }
    return expected(P, "TRUE or FALSE");
}

/* An MF field of numbers: one value without brackets, or [ v, v, ... ]; each value is
 * `per` numbers pushed to dst (doubles, or int32 when ints). */
static svam_status mf_numbers(vrml_parser *P, const char *field, int per, int ints,
                              svam__vec *dst)
{
    int bracket = P->tok.kind == TK_LBRACKET;
    svam_status st;
    if (bracket && (st = lex(P)))
        return st;
    do {
        int k;
        if (bracket && P->tok.kind == TK_RBRACKET)
            return lex(P);
        for (k = 0; k < per; k++) {
            double d;
            int32_t i;
            if ((st = ints ? integer(P, &i) : number(P, field, &d)) ||
                (st = svam__vec_push(P->ctx, dst, ints ? (void *)&i : (void *)&d, 1)))
                return st;
        }
        if ((st = progress(P)))
            return st;
    } while (bracket);
    return SVAM_OK;
}

static svam_status node(vrml_parser *P, uint32_t *out);

static int starts_node(vrml_parser *P)
{
    vrml_tok nx;
    if (word_is(&P->tok, "DEF") || word_is(&P->tok, "USE"))
        return 1;
    if (P->tok.kind != TK_WORD || is_number_start(&P->tok))
        return 0;
    return peek(P, &nx) == SVAM_OK && nx.kind == TK_LBRACE;
}

/* Append child to the list whose head is *head (order kept: walk to the end is avoided
 * by pushing at the head and reversing once the node is complete). */
static svam_status push_child(vrml_parser *P, uint32_t *head, uint32_t child)
{
    vrml_link l;
    if (P->links.len >= NONE)
        return svam__fail(P->ctx, SVAM_E_LIMIT, "%s: too many nodes", P->s.name);
    l.node = child;
    l.next = *head;
    *head = (uint32_t)P->links.len;
    return svam__vec_push(P->ctx, &P->links, &l, 1);
}

static uint32_t reverse_list(vrml_parser *P, uint32_t head)
{
    uint32_t prev = NONE;
    while (head != NONE) {
        vrml_link *l = &SVAM__VEC_AT(&P->links, vrml_link, head);
        uint32_t next = l->next;
        l->next = prev;
        prev = head;
        head = next;
    }
    return prev;
}

/* SFNode (a node or NULL) or MFNode ([ nodes ] or one node); each pushed to *head when
 * head is not NULL, else the single node goes to *one. */
static svam_status node_value(vrml_parser *P, uint32_t *head, uint32_t *one)
{
    svam_status st;
    uint32_t id;
    if (word_is(&P->tok, "NULL")) {
        if (one)
            *one = NONE;
        return lex(P);
    }
    if (head && P->tok.kind == TK_LBRACKET) {
        if ((st = lex(P)))
            return st;
        while (P->tok.kind != TK_RBRACKET) {
            if (!starts_node(P))
                return expected(P, "a node or ']'");
            if ((st = node(P, &id)) || (st = push_child(P, head, id)))
                return st;
        }
        return lex(P);
    }
    if (!starts_node(P))
        return expected(P, "a node");
    if ((st = node(P, &id)))
        return st;
    if (head)
        return push_child(P, head, id);
    *one = id;
    return SVAM_OK;
}

/* Any field value of a node we do not interpret: numbers, strings, TRUE/FALSE, nodes
 * (parsed, so that their DEFs count), or a bracketed list of those. */
static svam_status skip_value(vrml_parser *P, const vrml_tok *field)
{
    svam_status st;
    uint32_t ignored = NONE;
    int n = 0;
    if (P->tok.kind == TK_LBRACKET) {
        if ((st = lex(P)))
            return st;
        while (P->tok.kind != TK_RBRACKET) {
            if (starts_node(P)) {
                if ((st = node(P, &ignored)))
                    return st;
            } else if (P->tok.kind == TK_STRING || P->tok.kind == TK_WORD) {
                if ((st = lex(P)))
                    return st;
            } else {
                return expected(P, "a value or ']'");
            }
        }
        return lex(P);
    }
    if (starts_node(P) || word_is(&P->tok, "NULL"))
        return node_value(P, NULL, &ignored);
    while (P->tok.kind == TK_STRING || is_number_start(&P->tok) || word_is(&P->tok, "TRUE") ||
           word_is(&P->tok, "FALSE")) {
        if ((st = lex(P)))
            return st;
        n++;
    }
    if (n == 0) {
        char shown[40];
        svam__token_show(field->p, field->len, shown);
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: field '%s' has no value",
                          P->s.name, field->line, shown);
    }
    return SVAM_OK;
}

/* ---- nodes ----------------------------------------------------------------------------- */

/* Nodes that carry no surface: parsed and ignored. */
static const char *const ignored_nodes[] = {
    "Appearance", "Material", "ImageTexture", "MovieTexture", "PixelTexture",
    "TextureTransform", "TextureCoordinate", "Normal", "Color", "IndexedLineSet", "PointSet",
    "WorldInfo", "NavigationInfo", "Viewpoint", "Background", "Fog", "DirectionalLight",
    "PointLight", "SpotLight", "Sound", "AudioClip", "FontStyle", "TimeSensor", "TouchSensor",
    "ProximitySensor", "VisibilitySensor", "CylinderSensor", "PlaneSensor", "SphereSensor",
    "ColorInterpolator", "CoordinateInterpolator", "NormalInterpolator",
    "OrientationInterpolator", "PositionInterpolator", "ScalarInterpolator", "Script"};

/* Nodes whose geometry this reader cannot turn into triangles: refused, not dropped. */
static const char *const refused_nodes[] = {
    "Box", "Cone", "Cylinder", "Sphere", "Extrusion", "ElevationGrid", "Text", "Inline",
    "LOD", "Billboard"};

static int in_list(const vrml_tok *t, const char *const *list, size_t n)
{
    size_t k;
    for (k = 0; k < n; k++)
        if (word_is(t, list[k]))
            return 1;
    return 0;
}

static svam_status unknown_field(vrml_parser *P, const vrml_tok *field, const char *type)
{
    char shown[40];
    svam__token_show(field->p, field->len, shown);
    return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: '%s' is not a field of %s",
                      P->s.name, field->line, shown, type);
}

/* Fields of Transform, Group, Anchor and Collision. */
static svam_status grouping_field(vrml_parser *P, uint32_t id, const vrml_tok *f,
                                  const char *type, svam__vrml_transform *tf)
{
    static const char *const skipped[] = {"bboxCenter", "bboxSize", "description", "parameter",
                                          "url", "collide", "proxy"};
    uint32_t head;
    svam_status st;
    if (word_is(f, "children")) { /* the nodes may move while the children are parsed */
        head = NODE(P, id)->kids;
        st = node_value(P, &head, NULL);
        NODE(P, id)->kids = head;
        return st;
    }
    if (tf && word_is(f, "translation"))
        return numbers(P, "translation", tf->translation, 3);
    if (tf && word_is(f, "center"))
        return numbers(P, "center", tf->center, 3);
    if (tf && word_is(f, "scale"))
        return numbers(P, "scale", tf->scale, 3);
    if (tf && (word_is(f, "rotation") || word_is(f, "scaleOrientation"))) {
        double *r = word_is(f, "rotation") ? tf->rotation : tf->scale_orientation;
        if ((st = numbers(P, "rotation", r, 4)))
            return st;
        if (r[0] == 0 && r[1] == 0 && r[2] == 0) {
            if (r[3] != 0)
                return svam__fail(P->ctx, SVAM_E_PARSE,
                                  "%s: line %lu: rotation about the zero axis", P->s.name,
                                  f->line);
            r[2] = 1;
        }
        return SVAM_OK;
    }
    if (in_list(f, skipped, tf ? 2 : sizeof skipped / sizeof skipped[0]))
        return skip_value(P, f); /* Transform has the bounding box only */
    return unknown_field(P, f, type);
}

/* coordIndex: polygons separated by -1 (the last one may end without it); each polygon
 * is recorded with the line of its first corner, for the messages of faceset_finish. */
static svam_status coord_index(vrml_parser *P, uint32_t id, const vrml_tok *f)
{
    int bracket = P->tok.kind == TK_LBRACKET, open = 0;
    size_t before = P->idx.len, polys_before = P->polys.len;
    vrml_poly cur;
    svam_status st;
    if (NODE(P, id)->poly_count || NODE(P, id)->count)
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: coordIndex given twice",
                          P->s.name, f->line);
    memset(&cur, 0, sizeof cur);
    if (bracket && (st = lex(P)))
        return st;
    do {
        int32_t i;
        unsigned long line = P->tok.line;
        if (bracket && P->tok.kind == TK_RBRACKET) {
            if ((st = lex(P)))
                return st;
            break;
        }
        if ((st = integer(P, &i)))
            return st;
        if (i < -1)
            return svam__fail(P->ctx, SVAM_E_PARSE,
                              "%s: line %lu: coordIndex %ld (only -1 separates polygons)",
                              P->s.name, line, (long)i);
        if (i == -1) {
            if (!open)
                return svam__fail(P->ctx, SVAM_E_PARSE,
                                  "%s: line %lu: empty polygon in coordIndex (-1 with no corner "
                                  "before it)",
                                  P->s.name, line);
            if ((st = svam__vec_push(P->ctx, &P->polys, &cur, 1)))
                return st;
            open = 0;
            continue;
        }
        if (!open) {
            cur.start = P->idx.len;
            cur.n = 0;
            cur.line = line;
            open = 1;
        }
        cur.n++;
        if ((st = svam__vec_push(P->ctx, &P->idx, &i, 1)) || (st = progress(P)))
            return st;
    } while (bracket);
    if (open && (st = svam__vec_push(P->ctx, &P->polys, &cur, 1)))
        return st;
    NODE(P, id)->first = before;
    NODE(P, id)->count = P->idx.len - before;
    NODE(P, id)->poly_first = polys_before;
    NODE(P, id)->poly_count = P->polys.len - polys_before;
    return SVAM_OK;
}

static svam_status faceset_field(vrml_parser *P, uint32_t id, const vrml_tok *f)
{
    static const char *const skipped[] = {"color", "normal", "texCoord", "colorIndex",
                                          "colorPerVertex", "creaseAngle", "normalIndex",
                                          "normalPerVertex", "solid", "texCoordIndex"};
    svam_status st;
    if (word_is(f, "coord")) {
        uint32_t c = NONE;
        if ((st = node_value(P, NULL, &c)))
            return st;
        NODE(P, id)->ref = c;
        return SVAM_OK;
    }
    if (word_is(f, "coordIndex"))
        return coord_index(P, id, f);
    if (word_is(f, "ccw"))
        return boolean(P, &NODE(P, id)->ccw);
    if (word_is(f, "convex"))
        return boolean(P, &NODE(P, id)->convex);
    if (in_list(f, skipped, sizeof skipped / sizeof skipped[0]))
        return skip_value(P, f);
    return unknown_field(P, f, "IndexedFaceSet");
}

/* Checks of a complete IndexedFaceSet against its Coordinate: indices in range,
 * polygons of three corners or more, fan-splittable. */
static svam_status faceset_finish(vrml_parser *P, uint32_t id)
{
    vrml_node *nd = NODE(P, id);
    const vrml_node *c;
    const int32_t *idx = (const int32_t *)P->idx.data;
    const double *pts = (const double *)P->pts.data;
    size_t k, j;
    uint64_t tris = 0;
    if (nd->poly_count == 0)
        return SVAM_OK; /* no faces: no surface (the file as a whole must have some) */
    if (nd->ref == NONE || NODE(P, nd->ref)->kind != NK_COORD)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line %lu: IndexedFaceSet has coordIndex but no Coordinate node "
                          "in its coord field",
                          P->s.name, nd->line);
    c = NODE(P, nd->ref);
    for (k = 0; k < nd->poly_count; k++) {
        const vrml_poly *q = &SVAM__VEC_AT(&P->polys, vrml_poly, nd->poly_first + k);
        if (q->n < 3)
            return svam__fail(P->ctx, SVAM_E_PARSE,
                              "%s: line %lu: IndexedFaceSet (line %lu): polygon %zu has %zu "
                              "corners (needs at least 3)",
                              P->s.name, q->line, nd->line, k, q->n);
        for (j = 0; j < q->n; j++)
            if ((size_t)idx[q->start + j] >= c->count)
                return svam__fail(P->ctx, SVAM_E_PARSE,
                                  "%s: line %lu: IndexedFaceSet (line %lu): polygon %zu refers "
                                  "to point %ld, but its Coordinate (line %lu) has %zu points",
                                  P->s.name, q->line, nd->line, k, (long)idx[q->start + j],
                                  c->line, c->count);
        if (q->n > 3 && !svam__vrml_polygon_is_convex(pts + 3 * c->first, idx + q->start, q->n))
            return svam__fail(P->ctx, nd->convex ? SVAM_E_PARSE : SVAM_E_UNSUPPORTED,
                              nd->convex ? "%s: line %lu: IndexedFaceSet (line %lu): polygon %zu "
                                           "(%zu corners) is not convex, so it cannot be split "
                                           "into a fan (export triangles)"
                                         : "%s: line %lu: IndexedFaceSet (line %lu): polygon %zu "
                                           "(%zu corners) is concave (convex FALSE): concave "
                                           "polygons are not triangulated (export triangles)",
                              P->s.name, q->line, nd->line, k, q->n);
        tris += q->n - 2;
    }
    nd->tris = tris;
    return SVAM_OK;
}

/* A Switch shows its choice number `which` only (none when out of range): the list is
 * cut down to that one link. */
static uint32_t switch_choice(vrml_parser *P, uint32_t head, int32_t which)
{
    int32_t k;
    for (k = 0; head != NONE && k < which; k++)
        head = SVAM__VEC_AT(&P->links, vrml_link, head).next;
    if (which < 0 || head == NONE)
        return NONE;
    SVAM__VEC_AT(&P->links, vrml_link, head).next = NONE;
    return head;
}

/* Triangle counts, visit counts and heights of a finished node, from its children. */
static svam_status node_finish(vrml_parser *P, uint32_t id)
{
    vrml_node *nd = NODE(P, id);
    uint32_t l;
    int h = 0;
    svam_status st;
    nd->visits = 1;
    if (nd->kind == NK_FACESET && (st = faceset_finish(P, id)))
        return st;
    nd = NODE(P, id);
    if (nd->kind == NK_SHAPE && nd->ref != NONE) {
        const vrml_node *g = NODE(P, nd->ref);
        nd->tris = g->tris;
        nd->visits = sat_add(1, g->visits);
        h = g->height;
    }
    if (nd->kind == NK_GROUP || nd->kind == NK_TRANSFORM || nd->kind == NK_SWITCH) {
        nd->kids = reverse_list(P, nd->kids);
        if (nd->kind == NK_SWITCH)
            nd->kids = switch_choice(P, nd->kids, nd->which);
        for (l = nd->kids; l != NONE; l = SVAM__VEC_AT(&P->links, vrml_link, l).next) {
            const vrml_node *k = NODE(P, SVAM__VEC_AT(&P->links, vrml_link, l).node);
            nd->tris = sat_add(nd->tris, k->tris);
            nd->visits = sat_add(nd->visits, k->visits);
            if (k->height > h)
                h = k->height;
        }
    }
    nd->height = h + 1;
    if (nd->height > VRML_MAX_DEPTH)
        return svam__fail(P->ctx, SVAM_E_LIMIT,
                          "%s: line %lu: nodes nested more than %d deep (through USE)",
                          P->s.name, nd->line, VRML_MAX_DEPTH);
    if (nd->visits > VRML_MAX_VISITS)
        return svam__fail(P->ctx, SVAM_E_LIMIT,
                          "%s: line %lu: the scene expands into more than %llu node instances "
                          "(USE of USE)",
                          P->s.name, nd->line, (unsigned long long)VRML_MAX_VISITS);
    if (nd->tris > P->lim->max_triangles)
        return svam__fail(P->ctx, SVAM_E_LIMIT,
                          "%s: line %lu: more than %zu triangles (the max_triangles limit)",
                          P->s.name, nd->line, P->lim->max_triangles);
    return SVAM_OK;
}

static svam_status use_node(vrml_parser *P, uint32_t *out)
{
    size_t k;
    char shown[40];
    svam_status st;
    if ((st = lex(P)))
        return st;
    if (P->tok.kind != TK_WORD)
        return expected(P, "a name after USE");
    for (k = P->defs.len; k-- > 0;) {
        const vrml_def *d = &SVAM__VEC_AT(&P->defs, vrml_def, k);
        if (d->len == P->tok.len && memcmp(d->name, P->tok.p, d->len) == 0) {
            *out = d->node;
            return lex(P);
        }
    }
    svam__token_show(P->tok.p, P->tok.len, shown);
    return svam__fail(P->ctx, SVAM_E_PARSE,
                      "%s: line %lu: USE %s: no node of that name is defined before (DEF)",
                      P->s.name, P->tok.line, shown);
}

static svam_status node_body(vrml_parser *P, uint32_t id, const vrml_tok *type)
{
    svam__vrml_transform tf;
    svam_status st = SVAM_OK;
    int kind = NODE(P, id)->kind;
    char tname[40];
    svam__token_show(type->p, type->len, tname);
    memset(&tf, 0, sizeof tf);
    tf.scale[0] = tf.scale[1] = tf.scale[2] = 1;
    tf.rotation[2] = tf.scale_orientation[2] = 1;
    while (!st && P->tok.kind != TK_RBRACE) {
        vrml_tok f = P->tok;
        if (f.kind != TK_WORD || is_number_start(&f))
            return expected(P, "a field name or '}'");
        if ((st = lex(P)))
            return st;
        switch (kind) {
        case NK_GROUP: st = grouping_field(P, id, &f, tname, NULL); break;
        case NK_TRANSFORM: st = grouping_field(P, id, &f, tname, &tf); break;
        case NK_SHAPE:
            if (word_is(&f, "geometry")) {
                uint32_t g = NONE;
                if (!(st = node_value(P, NULL, &g)))
                    NODE(P, id)->ref = g;
                if (!st && g != NONE && NODE(P, g)->kind != NK_FACESET &&
                    NODE(P, g)->kind != NK_OTHER)
                    st = svam__fail(P->ctx, SVAM_E_PARSE,
                                    "%s: line %lu: Shape geometry is not a geometry node",
                                    P->s.name, f.line);
            } else if (word_is(&f, "appearance")) {
                st = skip_value(P, &f);
            } else {
                st = unknown_field(P, &f, "Shape");
            }
            break;
        case NK_FACESET: st = faceset_field(P, id, &f); break;
        case NK_SWITCH:
            if (word_is(&f, "whichChoice")) {
                st = integer(P, &NODE(P, id)->which);
            } else if (word_is(&f, "choice")) {
                uint32_t head = NODE(P, id)->kids;
                st = node_value(P, &head, NULL);
                NODE(P, id)->kids = head;
            } else {
                st = unknown_field(P, &f, "Switch");
            }
            break;
        case NK_COORD:
            if (word_is(&f, "point")) {
                size_t before = P->pts.len;
                if (NODE(P, id)->count)
                    return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: point given twice",
                                      P->s.name, f.line);
                NODE(P, id)->first = before / 3;
                st = mf_numbers(P, "point", 3, 0, &P->pts);
                NODE(P, id)->count = (P->pts.len - before) / 3;
            } else {
                st = unknown_field(P, &f, "Coordinate");
            }
            break;
        default: st = skip_value(P, &f); break;
        }
    }
    if (st)
        return st;
    if (kind == NK_TRANSFORM)
        svam__vrml_transform_matrix(&tf, NODE(P, id)->m);
    return lex(P); /* the '}' */
}

static int node_kind_of(const vrml_tok *t)
{
    if (word_is(t, "Transform"))
        return NK_TRANSFORM;
    if (word_is(t, "Group") || word_is(t, "Anchor") || word_is(t, "Collision"))
        return NK_GROUP;
    if (word_is(t, "Switch"))
        return NK_SWITCH;
    if (word_is(t, "Shape"))
        return NK_SHAPE;
    if (word_is(t, "IndexedFaceSet"))
        return NK_FACESET;
    if (word_is(t, "Coordinate"))
        return NK_COORD;
    return in_list(t, ignored_nodes, sizeof ignored_nodes / sizeof ignored_nodes[0]) ? NK_OTHER
                                                                                   : -1;
}

/* [DEF name] Type { fields }  or  USE name. */
static svam_status node(vrml_parser *P, uint32_t *out)
{
    vrml_tok def, type;
    vrml_node nd;
    uint32_t id;
    char shown[40];
    svam_status st;
    int has_def = 0;
    memset(&def, 0, sizeof def);
    if (word_is(&P->tok, "USE"))
        return use_node(P, out);
    if (word_is(&P->tok, "DEF")) {
        if ((st = lex(P)))
            return st;
        if (P->tok.kind != TK_WORD || is_number_start(&P->tok))
            return expected(P, "a name after DEF");
        def = P->tok;
        has_def = 1;
        if ((st = lex(P)))
            return st;
    }
    type = P->tok;
    svam__token_show(type.p, type.len, shown);
    if (type.kind != TK_WORD || is_number_start(&type))
        return expected(P, "a node type");
    if (in_list(&type, refused_nodes, sizeof refused_nodes / sizeof refused_nodes[0]))
        return svam__fail(P->ctx, SVAM_E_UNSUPPORTED,
                          "%s: line %lu: %s nodes are not supported (only IndexedFaceSet "
                          "geometry is read: export the model as triangles)",
                          P->s.name, type.line, shown);
    memset(&nd, 0, sizeof nd);
    nd.kind = node_kind_of(&type);
    if (nd.kind < 0)
        return svam__fail(P->ctx, SVAM_E_PARSE, "%s: line %lu: unknown node type '%s'",
                          P->s.name, type.line, shown);
    nd.line = type.line;
    nd.kids = nd.ref = NONE;
    nd.ccw = nd.convex = 1;
    nd.which = -1;
    svam__vrml_affine_identity(nd.m);
    if ((st = lex(P)))
        return st;
    if (P->tok.kind != TK_LBRACE)
        return expected(P, "'{' after the node type");
    if (++P->depth > VRML_MAX_DEPTH)
        return svam__fail(P->ctx, SVAM_E_LIMIT, "%s: line %lu: nodes nested more than %d deep",
                          P->s.name, type.line, VRML_MAX_DEPTH);
    if (P->nodes.len >= NONE)
        return svam__fail(P->ctx, SVAM_E_LIMIT, "%s: too many nodes", P->s.name);
    id = (uint32_t)P->nodes.len;
    if ((st = svam__vec_push(P->ctx, &P->nodes, &nd, 1)) || (st = lex(P)) ||
        (st = node_body(P, id, &type)) || (st = node_finish(P, id)))
        return st;
    P->depth--;
    if (has_def) { /* bound once complete: a node cannot USE itself */
        vrml_def d;
        d.name = def.p;
        d.len = def.len;
        d.node = id;
        if ((st = svam__vec_push(P->ctx, &P->defs, &d, 1)))
            return st;
    }
    *out = id;
    return SVAM_OK;
}

/* ---- output ------------------------------------------------------------------------------ */

static svam_status emit_faceset(vrml_parser *P, const vrml_node *nd, const double m[12])
{
    const vrml_node *c = NODE(P, nd->ref);
    const double *pts = (const double *)P->pts.data + 3 * c->first;
    const int32_t *idx = (const int32_t *)P->idx.data;
    int flip = !nd->ccw ^ (svam__vrml_affine_det(m) < 0);
    size_t k, j;
    svam_status st;
    for (k = 0; k < nd->poly_count; k++) {
        const vrml_poly *q = &SVAM__VEC_AT(&P->polys, vrml_poly, nd->poly_first + k);
        for (j = 1; j + 1 < q->n; j++) {
            double t[9];
            size_t a = (size_t)idx[q->start], b = (size_t)idx[q->start + j],
                   d = (size_t)idx[q->start + j + 1];
            svam__vrml_apply(m, pts + 3 * a, t);
            svam__vrml_apply(m, pts + 3 * (flip ? d : b), t + 3);
            svam__vrml_apply(m, pts + 3 * (flip ? b : d), t + 6);
            if (!(isfinite(t[0]) && isfinite(t[1]) && isfinite(t[2]) && isfinite(t[3]) &&
                  isfinite(t[4]) && isfinite(t[5]) && isfinite(t[6]) && isfinite(t[7]) &&
                  isfinite(t[8])))
                return svam__fail(P->ctx, SVAM_E_PARSE,
                                  "%s: line %lu: polygon %zu: a transformed coordinate is not "
                                  "finite (overflow in the Transform scale)",
                                  P->s.name, q->line, k);
            if ((st = svam__vec_push(P->ctx, &P->out, t, 9)))
                return st;
        }
    }
    return SVAM_OK;
}

static svam_status emit(vrml_parser *P, uint32_t id, const double parent[12])
{
    const vrml_node *nd = NODE(P, id);
    double m[12];
    uint32_t l;
    svam_status st;
    if (nd->tris == 0)
        return SVAM_OK;
    if (nd->kind == NK_SHAPE)
        return emit(P, nd->ref, parent);
    if (nd->kind == NK_FACESET)
        return emit_faceset(P, nd, parent);
    svam__vrml_affine_mul(parent, nd->m, m);
    for (l = nd->kids; l != NONE; l = SVAM__VEC_AT(&P->links, vrml_link, l).next)
        if ((st = emit(P, SVAM__VEC_AT(&P->links, vrml_link, l).node, m)))
            return st;
    return SVAM_OK;
}

static svam_status header(vrml_parser *P)
{
    const char *p = P->s.p;
    size_t n = (size_t)(P->s.end - p);
    if (n >= 10 && memcmp(p, "#VRML V1.0", 10) == 0)
        return svam__fail(P->ctx, SVAM_E_UNSUPPORTED,
                          "%s: line 1: VRML 1.0 is not supported (only VRML 2.0 / VRML97)",
                          P->s.name);
    if (n < 15 || memcmp(p, "#VRML V2.0 utf8", 15) != 0)
        return svam__fail(P->ctx, SVAM_E_PARSE,
                          "%s: line 1: not a VRML 2.0 file (the first line must start with "
                          "'#VRML V2.0 utf8')",
                          P->s.name);
    return SVAM_OK;
}

/* The top level: nodes, ROUTE statements (ignored: they animate, they do not shape). */
static svam_status top_level(vrml_parser *P, uint32_t *roots)
{
    svam_status st;
    uint32_t id;
    if ((st = header(P)) || (st = lex(P)))
        return st;
    while (P->tok.kind != TK_END) {
        if (word_is(&P->tok, "PROTO") || word_is(&P->tok, "EXTERNPROTO"))
            return svam__fail(P->ctx, SVAM_E_UNSUPPORTED,
                              "%s: line %lu: PROTO / EXTERNPROTO are not supported", P->s.name,
                              P->tok.line);
        if (word_is(&P->tok, "ROUTE")) {
            /* ROUTE node.event TO node.event */
            if ((st = lex(P)) || (st = lex(P)))
                return st;
            if (!word_is(&P->tok, "TO"))
                return expected(P, "TO in a ROUTE");
            if ((st = lex(P)))
                return st;
            if (P->tok.kind != TK_WORD)
                return expected(P, "the target of a ROUTE");
            if ((st = lex(P)))
                return st;
            continue;
        }
        if (!starts_node(P))
            return expected(P, "a node");
        if ((st = node(P, &id)) || (st = push_child(P, roots, id)))
            return st;
    }
    *roots = reverse_list(P, *roots);
    return SVAM_OK;
}

svam_status svam__read_vrml(svam_ctx *ctx, const char *data, size_t size, const char *name,
                            const svam__read_limits *lim, svam_mesh *out)
{
    vrml_parser P;
    svam_status st;
    uint32_t roots = NONE, l;
    uint64_t tris = 0;
    double id[12];
    memset(&P, 0, sizeof P);
    P.ctx = ctx;
    P.lim = lim;
    P.size = size;
    P.next_progress = SVAM__PROGRESS_EVERY;
    svam__text_init(&P.s, data, size, name);
    svam__vec_init(&P.nodes, sizeof(vrml_node));
    svam__vec_init(&P.links, sizeof(vrml_link));
    svam__vec_init(&P.pts, sizeof(double));
    svam__vec_init(&P.idx, sizeof(int32_t));
    svam__vec_init(&P.polys, sizeof(vrml_poly));
    svam__vec_init(&P.defs, sizeof(vrml_def));
    svam__vec_init(&P.out, sizeof(double));
    st = top_level(&P, &roots);
    for (l = roots; !st && l != NONE; l = SVAM__VEC_AT(&P.links, vrml_link, l).next)
        tris = sat_add(tris, NODE(&P, SVAM__VEC_AT(&P.links, vrml_link, l).node)->tris);
    if (!st && tris > lim->max_triangles)
        st = svam__fail(ctx, SVAM_E_LIMIT, "%s: more than %zu triangles (the max_triangles limit)",
                        name, lim->max_triangles);
    if (!st && tris == 0)
        st = svam__fail(ctx, SVAM_E_PARSE, "%s: VRML file with no triangles (no IndexedFaceSet "
                        "with faces)", name);
    if (!st)
        st = svam__vec_reserve(ctx, &P.out, (size_t)tris * 9);
    svam__vrml_affine_identity(id);
    for (l = roots; !st && l != NONE; l = SVAM__VEC_AT(&P.links, vrml_link, l).next)
        st = emit(&P, SVAM__VEC_AT(&P.links, vrml_link, l).node, id);
    svam__vec_free(ctx, &P.nodes);
    svam__vec_free(ctx, &P.links);
    svam__vec_free(ctx, &P.pts);
    svam__vec_free(ctx, &P.idx);
    svam__vec_free(ctx, &P.polys);
    svam__vec_free(ctx, &P.defs);
    if (st) {
        svam__vec_free(ctx, &P.out);
        return st;
    }
    return svam__mesh_from_soup(ctx, (double *)svam__vec_release(&P.out), (size_t)tris, out);
}
