/* render/picture.c — section pictures: SVG paths and scanline-filled PNG images.
 * Based on: the scanline polygon fill with an active edge table (Foley, van Dam et al.,
 * "Computer Graphics: Principles and Practice", §3.6) sampling pixel centres, with the
 * nonzero / even-odd winding rules of SVG 1.1 §11.3; lines as distance-to-segment disks. */
#include "svam/render.h"
#include "core/internal.h"
#include <math.h>
#include <stdlib.h>

#define MAX_SIDE 16384u

void svam_render_style_init(svam_render_style *s)
{
    memset(s, 0, sizeof *s);
    s->struct_size = sizeof *s;
    s->width = 1200;
    s->background = SVAM_RENDER_RGB_BACKGROUND;
    s->margin = 10;
    s->line_width = 2;
    s->fill_rule = SVAM_RENDER_NONZERO;
}

void svam_render_rgb_free(svam_ctx *ctx, uint8_t *rgb)
{
    svam__free(ctx, rgb);
}

/* Picture frame: plane point (u, v) ↦ picture (x, y) = (ox + s·u, oy − s·v). */
typedef struct frame {
    uint32_t w, h;
    double s, ox, oy;
} frame;

/* All layers' sections, computed once. */
typedef struct scene {
    svam_polygons *poly; /* #n */
    size_t n;
    frame f;
} scene;

static void scene_free(svam_ctx *ctx, scene *sc)
{
    size_t i;
    if (sc->poly)
        for (i = 0; i < sc->n; i++)
            svam_polygons_free(ctx, &sc->poly[i]);
    svam__free(ctx, sc->poly);
    memset(sc, 0, sizeof *sc);
}

static void mesh_view(const svam_render_layer *layers, size_t n, int axis, double view[4])
{
    static const int U[3] = {1, 0, 0}, W[3] = {2, 2, 1};
    size_t i, k;
    int any = 0;
    for (i = 0; i < n; i++)
        for (k = 0; k < layers[i].mesh->nv; k++) {
            const double *p = layers[i].mesh->V + 3 * k;
            double u = p[U[axis]], v = p[W[axis]];
            if (!any || u < view[0])
                view[0] = u;
            if (!any || v < view[1])
                view[1] = v;
            if (!any || u > view[2])
                view[2] = u;
            if (!any || v > view[3])
                view[3] = v;
            any = 1;
        }
    if (!any)
        view[0] = view[1] = view[2] = view[3] = 0;
}

static svam_status make_frame(svam_ctx *ctx, const svam_render_style *st,
                              const svam_render_layer *layers, size_t n, int axis, frame *f)
{
    double view[4], du, dv, avail;
    if (st->has_view)
        memcpy(view, st->view, sizeof view);
    else
        mesh_view(layers, n, axis, view);
    if (!isfinite(view[0]) || !isfinite(view[1]) || !isfinite(view[2]) || !isfinite(view[3]) ||
        view[2] < view[0] || view[3] < view[1])
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: invalid view window");
    du = view[2] - view[0] > 0 ? view[2] - view[0] : 1;
    dv = view[3] - view[1] > 0 ? view[3] - view[1] : 1;
    f->w = st->width;
    avail = (double)f->w - 2 * st->margin;
    if (!(avail > 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: width %lu leaves no room inside "
                          "the margin", (unsigned long)f->w);
    if (st->height) {
        f->h = st->height;
    } else {
        double h = floor(avail * dv / du + 2 * st->margin + 0.5);
        f->h = h < 1 ? 1 : h > MAX_SIDE ? MAX_SIDE : (uint32_t)h;
    }
    if (!((double)f->h - 2 * st->margin > 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: height %lu leaves no room inside "
                          "the margin", (unsigned long)f->h);
    f->s = avail / du;
    if (((double)f->h - 2 * st->margin) / dv < f->s)
        f->s = ((double)f->h - 2 * st->margin) / dv;
    f->ox = 0.5 * f->w - f->s * 0.5 * (view[0] + view[2]);
    f->oy = 0.5 * f->h + f->s * 0.5 * (view[1] + view[3]);
    return SVAM_OK;
}

static svam_status check_style(svam_ctx *ctx, const svam_render_style *st)
{
    if (svam__options_check(ctx, st, sizeof *st, "svam_render_style"))
        return SVAM_E_INVALID_ARG;
    if (st->width == 0 || st->width > MAX_SIDE || st->height > MAX_SIDE)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: picture size %lux%lu is not in "
                          "1..%u", (unsigned long)st->width, (unsigned long)st->height, MAX_SIDE);
    if (!(st->margin >= 0) || !isfinite(st->margin) || !(st->line_width > 0) ||
        !isfinite(st->line_width))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: margin or line width out of range");
    if (st->fill_rule != SVAM_RENDER_NONZERO && st->fill_rule != SVAM_RENDER_EVEN_ODD)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: unknown fill rule %d", st->fill_rule);
    return SVAM_OK;
}

static void layer_name(const svam_render_layer *l, size_t i, char *buf, size_t cap)
{
    if (l->name) {
        size_t k;
        for (k = 0; l->name[k] && k + 1 < cap; k++)
            buf[k] = l->name[k];
        buf[k] = '\0';
    } else {
        char tmp[32];
        size_t k = 0, j = 0;
        unsigned long x = (unsigned long)i + 1;
        do
            tmp[k++] = (char)('0' + x % 10);
        while ((x /= 10) && k < sizeof tmp);
        memcpy(buf, "layer_", 7);
        while (k && j < 20)
            buf[6 + j++] = tmp[--k];
        buf[6 + j] = '\0';
    }
}

static int name_ok(const char *s)
{
    if (!*s)
        return 0;
    for (; *s; s++)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') ||
              *s == '_' || *s == '-'))
            return 0;
    return 1;
}

/* style, or the defaults written to *def when style is NULL */
static const svam_render_style *style_or_default(const svam_render_style *style,
                                                 svam_render_style *def)
{
    if (style)
        return style;
    svam_render_style_init(def);
    return def;
}

static svam_status scene_build(svam_ctx *ctx, const svam_render_layer *layers, size_t n,
                               int axis, double value, const svam_render_style *style,
                               scene *sc)
{
    svam_render_style def;
    size_t i;
    svam_status st;
    memset(sc, 0, sizeof *sc);
    style = style_or_default(style, &def);
    if (!layers || n == 0)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: no layers");
    for (i = 0; i < n; i++) {
        char name[64];
        layer_name(&layers[i], i, name, sizeof name);
        if (!layers[i].mesh)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: layer %lu has no mesh",
                              (unsigned long)i);
        if (!name_ok(name))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: layer name '%s' may only hold "
                              "letters, digits, '_' and '-'", name);
    }
    st = check_style(ctx, style);
    if (!st && (axis < 0 || axis > 2))
        st = svam__fail(ctx, SVAM_E_INVALID_ARG, "render: axis %d is not 0, 1 or 2", axis);
    if (!st)
        st = make_frame(ctx, style, layers, n, axis, &sc->f);
    if (st)
        return st;
    sc->poly = (svam_polygons *)svam__calloc(ctx, n, sizeof *sc->poly);
    if (!sc->poly)
        return svam__nomem(ctx, "render layers");
    sc->n = n;
    for (i = 0; i < n && !st; i++) {
        char name[64];
        size_t k;
        layer_name(&layers[i], i, name, sizeof name);
        st = svam_render_section(ctx, layers[i].mesh, axis, value, &sc->poly[i]);
        if (st)
            svam__prefix(ctx, st, "%s", name);
        for (k = 0; !st && layers[i].loop_group && k < sc->poly[i].nloops; k++)
            if (layers[i].loop_group[k] < -1 || layers[i].loop_group[k] >= (int32_t)layers[i].ngroups ||
                !layers[i].group_rgb)
                st = svam__fail(ctx, SVAM_E_INVALID_ARG, "render: %s: loop %lu has group %ld "
                                "(of %lu, group_rgb %s)", name, (unsigned long)k,
                                (long)layers[i].loop_group[k], (unsigned long)layers[i].ngroups,
                                layers[i].group_rgb ? "set" : "NULL");
    }
    if (st)
        scene_free(ctx, sc);
    return st;
}

/* ---- raster ------------------------------------------------------------------------ */

typedef struct edge {
    double y0, y1;   /* y0 < y1 (picture units) */
    double x0, dxdy; /* x at y0, slope */
    int dir;         /* +1 downward in the loop's order, −1 upward */
} edge;

typedef struct cross {
    double x;
    int dir;
} cross;

static int edge_cmp(const void *pa, const void *pb)
{
    const edge *a = (const edge *)pa, *b = (const edge *)pb;
    if (a->y0 != b->y0)
        return a->y0 < b->y0 ? -1 : 1;
    if (a->x0 != b->x0)
        return a->x0 < b->x0 ? -1 : 1;
    return a->dir - b->dir;
}

static int cross_cmp(const void *pa, const void *pb)
{
    const cross *a = (const cross *)pa, *b = (const cross *)pb;
    if (a->x != b->x)
        return a->x < b->x ? -1 : 1;
    return a->dir - b->dir;
}

static void to_pic(const frame *f, const double *p, double *x, double *y)
{
    *x = f->ox + f->s * p[0];
    *y = f->oy - f->s * p[1];
}

static svam_status build_edges(svam_ctx *ctx, const frame *f, const svam_polygons *p,
                               edge **out, size_t *ne)
{
    size_t k, i, m = 0;
    edge *e = (edge *)svam__malloc_array(ctx, p->np ? p->np : 1, sizeof *e);
    if (!e)
        return svam__nomem(ctx, "render edges");
    for (k = 0; k < p->nloops; k++) {
        size_t s = p->start[k], n = p->start[k + 1] - s;
        for (i = 0; i < n; i++) {
            double xa, ya, xb, yb;
            to_pic(f, p->P + 2 * (s + i), &xa, &ya);
            to_pic(f, p->P + 2 * (s + (i + 1) % n), &xb, &yb);
            if (ya == yb)
                continue; /* horizontal: never crosses a pixel-centre row */
            e[m].dir = ya < yb ? 1 : -1;
            if (ya > yb) {
                double t = xa;
                xa = xb;
                xb = t;
                t = ya;
                ya = yb;
                yb = t;
            }
            e[m].y0 = ya;
            e[m].y1 = yb;
            e[m].x0 = xa;
            e[m].dxdy = (xb - xa) / (yb - ya);
            m++;
        }
    }
    qsort(e, m, sizeof *e, edge_cmp);
    *out = e;
    *ne = m;
    return SVAM_OK;
}

static void put_px(uint8_t *rgb, const frame *f, uint32_t i, uint32_t j, uint32_t c)
{
    uint8_t *px = rgb + 3 * ((size_t)j * f->w + i);
    px[0] = (uint8_t)(c >> 16);
    px[1] = (uint8_t)(c >> 8);
    px[2] = (uint8_t)c;
}

static void fill_span(uint8_t *rgb, const frame *f, uint32_t j, double xa, double xb, uint32_t c)
{
    /* pixel i is inside when its centre i + 0.5 lies in [xa, xb) */
    double ia = ceil(xa - 0.5), ib = ceil(xb - 0.5);
    uint32_t i, lo, hi;
    if (ia < 0)
        ia = 0;
    if (ib > f->w)
        ib = f->w;
    if (!(ia < ib))
        return;
    lo = (uint32_t)ia;
    hi = (uint32_t)ib;
    for (i = lo; i < hi; i++)
        put_px(rgb, f, i, j, c);
}

/* Scanline fill with an active edge list over rows of pixel centres. */
static svam_status fill_polygons(svam_ctx *ctx, const frame *f, const svam_polygons *p,
                                 int rule, uint32_t c, uint8_t *rgb)
{
    edge *e = NULL;
    size_t ne = 0, next = 0, na = 0, k;
    size_t *active;
    cross *cr;
    uint32_t j;
    svam_status st = build_edges(ctx, f, p, &e, &ne);
    if (st)
        return st;
    active = (size_t *)svam__malloc_array(ctx, ne ? ne : 1, sizeof *active);
    cr = (cross *)svam__malloc_array(ctx, ne ? ne : 1, sizeof *cr);
    if (!active || !cr) {
        svam__free(ctx, e);
        svam__free(ctx, active);
        svam__free(ctx, cr);
        return svam__nomem(ctx, "render scanlines");
    }
    for (j = 0; j < f->h; j++) {
        double y = j + 0.5;
        size_t nc = 0, keep = 0;
        int wind = 0;
        while (next < ne && e[next].y0 <= y)
            active[na++] = next++;
        for (k = 0; k < na; k++) {
            const edge *a = &e[active[k]];
            if (a->y1 <= y)
                continue; /* half-open [y0, y1): shared endpoints counted once */
            active[keep++] = active[k];
            if (a->y0 <= y) {
                cr[nc].x = a->x0 + (y - a->y0) * a->dxdy;
                cr[nc].dir = a->dir;
                nc++;
            }
        }
        na = keep;
        qsort(cr, nc, sizeof *cr, cross_cmp);
        for (k = 0; k + 1 < nc; k++) {
            wind += rule == SVAM_RENDER_EVEN_ODD ? 1 : cr[k].dir;
            if (rule == SVAM_RENDER_EVEN_ODD ? (wind & 1) : wind != 0)
                fill_span(rgb, f, j, cr[k].x, cr[k + 1].x, c);
        }
    }
    svam__free(ctx, e);
    svam__free(ctx, active);
    svam__free(ctx, cr);
    return SVAM_OK;
}

/* Every pixel whose centre is within half the line width of a segment. */
static void stroke_segment(uint8_t *rgb, const frame *f, double xa, double ya, double xb,
                           double yb, double half, uint32_t c)
{
    double x0 = floor((xa < xb ? xa : xb) - half), x1 = ceil((xa > xb ? xa : xb) + half);
    double y0 = floor((ya < yb ? ya : yb) - half), y1 = ceil((ya > yb ? ya : yb) + half);
    double dx = xb - xa, dy = yb - ya, len2 = dx * dx + dy * dy, x, y;
    if (x0 < 0)
        x0 = 0;
    if (y0 < 0)
        y0 = 0;
    if (x1 > f->w)
        x1 = f->w;
    if (y1 > f->h)
        y1 = f->h;
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++) {
            double px = x + 0.5 - xa, py = y + 0.5 - ya, t = 0, qx, qy;
            if (len2 > 0) {
                t = (px * dx + py * dy) / len2;
                t = t < 0 ? 0 : t > 1 ? 1 : t;
            }
            qx = px - t * dx;
            qy = py - t * dy;
            if (qx * qx + qy * qy <= half * half)
                put_px(rgb, f, (uint32_t)x, (uint32_t)y, c);
        }
}

static void stroke_polygons(const frame *f, const svam_polygons *p, double width, uint32_t c,
                            uint8_t *rgb)
{
    size_t k, i;
    for (k = 0; k < p->nloops; k++) {
        size_t s = p->start[k], n = p->start[k + 1] - s;
        for (i = 0; i < n; i++) {
            double xa, ya, xb, yb;
            to_pic(f, p->P + 2 * (s + i), &xa, &ya);
            to_pic(f, p->P + 2 * (s + (i + 1) % n), &xb, &yb);
            stroke_segment(rgb, f, xa, ya, xb, yb, 0.5 * width, c);
        }
    }
}

/* The loops of p in group g (grp: one per loop) as polygons of their own (copied). */
static svam_status group_loops(svam_ctx *ctx, const svam_polygons *p, const int32_t *grp,
                               int32_t g, svam_polygons *out)
{
    size_t k, np = 0, nl = 0;
    memset(out, 0, sizeof *out);
    for (k = 0; k < p->nloops; k++)
        if (grp[k] == g)
            np += p->start[k + 1] - p->start[k], nl++;
    if (!nl)
        return SVAM_OK;
    out->P = (double *)svam__malloc_array(ctx, np, 2 * sizeof *out->P);
    out->start = (size_t *)svam__malloc_array(ctx, nl + 1, sizeof *out->start);
    if (!out->P || !out->start) {
        svam_polygons_free(ctx, out);
        return svam__nomem(ctx, "render groups");
    }
    for (k = 0; k < p->nloops; k++)
        if (grp[k] == g) {
            size_t n = p->start[k + 1] - p->start[k];
            out->start[out->nloops++] = out->np;
            memcpy(out->P + 2 * out->np, p->P + 2 * p->start[k], 2 * n * sizeof *out->P);
            out->np += n;
        }
    out->start[out->nloops] = out->np;
    return SVAM_OK;
}

/* Fill layer l's section p: all in l->rgb, or group by group (-1 first). */
static svam_status fill_layer(svam_ctx *ctx, const frame *f, const svam_polygons *p,
                              const svam_render_layer *l, int rule, uint8_t *rgb)
{
    svam_status st = SVAM_OK;
    int32_t g;
    if (!l->loop_group)
        return fill_polygons(ctx, f, p, rule, l->rgb, rgb);
    for (g = -1; g < (int32_t)l->ngroups && !st; g++) {
        svam_polygons sub;
        st = group_loops(ctx, p, l->loop_group, g, &sub);
        if (!st && sub.nloops)
            st = fill_polygons(ctx, f, &sub, rule, g < 0 ? l->rgb : l->group_rgb[g], rgb);
        svam_polygons_free(ctx, &sub);
    }
    return st;
}

static svam_status raster(svam_ctx *ctx, const scene *sc, const svam_render_layer *layers,
                          const svam_render_style *style, uint8_t **out)
{
    const frame *f = &sc->f;
    uint8_t *rgb = (uint8_t *)svam__malloc_array(ctx, (size_t)f->w * f->h, 3);
    size_t i, j;
    svam_status st = SVAM_OK;
    if (!rgb)
        return svam__nomem(ctx, "render image");
    for (j = 0; j < f->h; j++)
        for (i = 0; i < f->w; i++)
            put_px(rgb, f, (uint32_t)i, (uint32_t)j, style->background);
    for (i = 0; i < sc->n && !st; i++) {
        if (layers[i].outline)
            stroke_polygons(f, &sc->poly[i], style->line_width, layers[i].rgb, rgb);
        else
            st = fill_layer(ctx, f, &sc->poly[i], &layers[i], style->fill_rule, rgb);
    }
    if (st) {
        svam__free(ctx, rgb);
        return st;
    }
    *out = rgb;
    return SVAM_OK;
}

svam_status svam_render_section_rgb(svam_ctx *ctx, const svam_render_layer *layers, size_t n,
                                    int axis, double value, const svam_render_style *style,
                                    uint8_t **rgb, uint32_t *width, uint32_t *height)
{
    svam_render_style def;
    scene sc;
    svam_status st;
    if (!rgb || !width || !height)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "render: no output");
    *rgb = NULL;
    *width = *height = 0;
    style = style_or_default(style, &def);
    st = scene_build(ctx, layers, n, axis, value, style, &sc);
    if (st)
        return st;
    st = raster(ctx, &sc, layers, style, rgb);
    if (!st) {
        *width = sc.f.w;
        *height = sc.f.h;
    }
    scene_free(ctx, &sc);
    return st;
}

svam_status svam_render_section_png_to(svam_ctx *ctx, svam_io_writer *w,
                                       const svam_render_layer *layers, size_t n, int axis,
                                       double value, const svam_render_style *style)
{
    uint8_t *rgb;
    uint32_t wd, ht;
    svam_status st = svam_render_section_rgb(ctx, layers, n, axis, value, style, &rgb, &wd, &ht);
    if (st)
        return st;
    st = svam_io_write_png_to(w, wd, ht, rgb);
    svam__free(ctx, rgb);
    return st;
}

/* A picture written by one of the _to functions. */
typedef svam_status (*section_writer)(svam_ctx *ctx, svam_io_writer *w,
                                      const svam_render_layer *layers, size_t n, int axis,
                                      double value, const svam_render_style *style);

/* The picture of fn written to path all or nothing (a transaction of one file: a failure
 * leaves whatever was at path untouched). */
static svam_status section_to_file(svam_ctx *ctx, const char *path, section_writer fn,
                                   const svam_render_layer *layers, size_t n, int axis,
                                   double value, const svam_render_style *style)
{
    svam_io_txn *t;
    svam_io_writer *w;
    svam_status st = svam_io_txn_begin(ctx, NULL, &t);
    if (st)
        return st;
    st = svam_io_txn_add(t, path, &w);
    if (!st)
        st = fn(ctx, w, layers, n, axis, value, style);
    if (st) {
        svam_io_txn_abort(t);
        return st;
    }
    return svam_io_txn_commit(t);
}

svam_status svam_render_section_png(svam_ctx *ctx, const char *path,
                                    const svam_render_layer *layers, size_t n, int axis,
                                    double value, const svam_render_style *style)
{
    return section_to_file(ctx, path, svam_render_section_png_to, layers, n, axis, value,
                           style);
}

/* ---- SVG --------------------------------------------------------------------------- */

/* x rounded to 1/1000 with '.', from integers only (independent of the C locale). */
static svam_status put_fixed(svam_io_writer *w, double x)
{
    char buf[48];
    long long k = (long long)floor(x * 1000 + 0.5), ip;
    int neg = k < 0, n = 0, d;
    char rev[32];
    size_t len = 0;
    if (neg)
        k = -k;
    ip = k / 1000;
    do
        rev[n++] = (char)('0' + ip % 10);
    while ((ip /= 10) && n < 30);
    if (neg)
        buf[len++] = '-';
    while (n)
        buf[len++] = rev[--n];
    buf[len++] = '.';
    d = (int)(k % 1000);
    buf[len++] = (char)('0' + d / 100);
    buf[len++] = (char)('0' + d / 10 % 10);
    buf[len++] = (char)('0' + d % 10);
    return svam_io_write(w, buf, len);
}

static svam_status put_hex(svam_io_writer *w, uint32_t c)
{
    static const char hx[] = "0123456789abcdef";
    char b[7];
    int i;
    b[0] = '#';
    for (i = 0; i < 6; i++)
        b[1 + i] = hx[(c >> (20 - 4 * i)) & 15u];
    return svam_io_write(w, b, 7);
}

static svam_status svg_path_data(svam_io_writer *w, const frame *f, const svam_polygons *p)
{
    size_t k, i;
    svam_status st = SVAM_OK;
    for (k = 0; k < p->nloops && !st; k++) {
        for (i = p->start[k]; i < p->start[k + 1] && !st; i++) {
            double x, y;
            to_pic(f, p->P + 2 * i, &x, &y);
            st = svam_io_puts(w, i == p->start[k] ? "M" : "L");
            if (!st)
                st = put_fixed(w, x);
            if (!st)
                st = svam_io_puts(w, " ");
            if (!st)
                st = put_fixed(w, y);
        }
        if (!st)
            st = svam_io_puts(w, "Z");
    }
    return st;
}

/* One <path> of layer l: p in colour rgb, id name (and "_<g>" for g >= 0). */
static svam_status svg_path(svam_io_writer *w, const scene *sc, const svam_render_layer *l,
                            const char *name, int32_t g, uint32_t rgb, const svam_polygons *p,
                            const svam_render_style *style)
{
    svam_status st;
    st = g < 0 ? svam_io_printf(w, "<path id=\"%s\" ", name)
               : svam_io_printf(w, "<path id=\"%s_%ld\" ", name, (long)g);
    if (!st && l->outline) {
        st = svam_io_puts(w, "fill=\"none\" stroke=\"");
        if (!st)
            st = put_hex(w, rgb);
        if (!st)
            st = svam_io_puts(w, "\" stroke-linejoin=\"round\" stroke-width=\"");
        if (!st)
            st = put_fixed(w, style->line_width);
    } else if (!st) {
        st = svam_io_puts(w, "stroke=\"none\" fill-rule=\"");
        if (!st)
            st = svam_io_puts(w, style->fill_rule == SVAM_RENDER_EVEN_ODD ? "evenodd" : "nonzero");
        if (!st)
            st = svam_io_puts(w, "\" fill=\"");
        if (!st)
            st = put_hex(w, rgb);
    }
    if (!st)
        st = svam_io_puts(w, "\" d=\"");
    if (!st)
        st = svg_path_data(w, &sc->f, p);
    if (!st)
        st = svam_io_puts(w, "\"/>\n");
    return st;
}

static svam_status svg_layer(svam_ctx *ctx, svam_io_writer *w, const scene *sc,
                             const svam_render_layer *l, size_t i, const svam_render_style *style)
{
    char name[64];
    svam_status st = SVAM_OK;
    int32_t g;
    layer_name(l, i, name, sizeof name);
    if (!l->loop_group || l->outline)
        return svg_path(w, sc, l, name, -1, l->rgb, &sc->poly[i], style);
    for (g = -1; g < (int32_t)l->ngroups && !st; g++) {
        svam_polygons sub;
        st = group_loops(ctx, &sc->poly[i], l->loop_group, g, &sub);
        if (!st && sub.nloops)
            st = svg_path(w, sc, l, name, g, g < 0 ? l->rgb : l->group_rgb[g], &sub, style);
        svam_polygons_free(ctx, &sub);
    }
    return st;
}

svam_status svam_render_section_svg_to(svam_ctx *ctx, svam_io_writer *w,
                                       const svam_render_layer *layers, size_t n, int axis,
                                       double value, const svam_render_style *style)
{
    svam_render_style def;
    scene sc;
    size_t i;
    svam_status st;
    style = style_or_default(style, &def);
    st = scene_build(ctx, layers, n, axis, value, style, &sc);
    if (st)
        return st;
    st = svam_io_printf(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                           "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" "
                           "width=\"%lu\" height=\"%lu\" viewBox=\"0 0 %lu %lu\">\n"
                           "<rect x=\"0\" y=\"0\" width=\"%lu\" height=\"%lu\" fill=\"",
                        (unsigned long)sc.f.w, (unsigned long)sc.f.h, (unsigned long)sc.f.w,
                        (unsigned long)sc.f.h, (unsigned long)sc.f.w, (unsigned long)sc.f.h);
    if (!st)
        st = put_hex(w, style->background);
    if (!st)
        st = svam_io_puts(w, "\"/>\n");
    for (i = 0; i < n && !st; i++)
        if (sc.poly[i].nloops)
            st = svg_layer(ctx, w, &sc, &layers[i], i, style);
    if (!st)
        st = svam_io_puts(w, "</svg>\n");
    scene_free(ctx, &sc);
    return st;
}

svam_status svam_render_section_svg(svam_ctx *ctx, const char *path,
                                    const svam_render_layer *layers, size_t n, int axis,
                                    double value, const svam_render_style *style)
{
    return section_to_file(ctx, path, svam_render_section_svg_to, layers, n, axis, value,
                           style);
}
