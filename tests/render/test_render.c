/* tests/render/test_render.c — exact plane sections (loop counts, analytic areas,
 * orientation, vertices on the plane), section pictures re-read (PNG CRCs, pixel counts
 * against polygon areas; SVG paths) and the two-material 3MF in unzip and PrusaSlicer.
 * Based on: analytic sections of boxes, polyhedral spheres and tori; PNG / zlib specs. */
#define _XOPEN_SOURCE 700
#include "harness.h"
#include "render_shapes.h"
#include "svam/io.h"
#include "svam/render.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


/* ---- helpers ----------------------------------------------------------------------- */

typedef struct cut {
    size_t nloops;
    double area, pos, neg;
} cut;

static cut section(const svam_mesh *m, int axis, double value)
{
    test_alloc ta;
    svam_ctx ctx;
    svam_polygons p;
    cut c;
    size_t k;
    memset(&c, 0, sizeof c);
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_render_section(&ctx, m, axis, value, &p), SVAM_OK);
    c.nloops = p.nloops;
    for (k = 0; k < p.nloops; k++) {
        double a = svam_polygon_area(&p, k);
        CHECK(p.start[k + 1] - p.start[k] >= 3);
        if (a > 0)
            c.pos += a;
        else
            c.neg += a;
    }
    c.area = svam_polygons_area(&p);
    CHECK(p.nloops == 0 || p.start[p.nloops] == p.np);
    svam_polygons_free(&ctx, &p);
    CHECK_NO_LEAKS(&ta);
    return c;
}

/* Area of the regular n-gon inscribed in a circle of radius r. */
static double ngon_area(int n, double r)
{
    return 0.5 * n * r * r * sin(2 * PI / n);
}

/* ---- sections ------------------------------------------------------------------------ */

TEST(section_of_cube_is_one_ccw_unit_square_on_every_axis)
{
    svam_mesh m = box(0, 0, 0, 1, 1, 1);
    int axis;
    for (axis = 0; axis < 3; axis++) {
        cut c = section(&m, axis, 0.5);
        CHECK(c.nloops == 1);
        CHECK(c.area == 1.0);
        CHECK(c.neg == 0);
        c = section(&m, axis, 0.25);
        CHECK(c.nloops == 1 && c.area == 1.0);
    }
    free_mesh(&m);
}

TEST(section_through_cube_faces_is_the_limit_from_below)
{
    /* a vertex on the plane counts as above: the cut is that of value − ε */
    svam_mesh m = box(0, 0, 0, 1, 1, 1);
    int axis;
    for (axis = 0; axis < 3; axis++) {
        cut lo = section(&m, axis, 0.0), hi = section(&m, axis, 1.0);
        CHECK_MSG(lo.nloops == 0 && lo.area == 0, "axis %d bottom face: %lu loops", axis,
                  (unsigned long)lo.nloops);
        CHECK_MSG(hi.nloops == 1 && hi.area == 1.0, "axis %d top face: %lu loops area %g", axis,
                  (unsigned long)hi.nloops, hi.area);
    }
    free_mesh(&m);
}

TEST(section_through_an_edge_or_a_vertex_is_consistent)
{
    /* a cube turned 45 degrees about z: the planes x = ±1 hold only a vertical edge */
    svam_mesh d = box(0, 0, 0, 1, 1, 1), o = octahedron();
    size_t i;
    cut c;
    for (i = 0; i < 8; i++) {
        double x = d.V[3 * i], y = d.V[3 * i + 1];
        d.V[3 * i] = x + y - 1;  /* (0,0)→(−1,0) (1,1)→(1,0) (1,0),(0,1)→(0,∓1)... */
        d.V[3 * i + 1] = y - x;
    }
    c = section(&d, 0, 1.0);
    CHECK(c.nloops == 0 && c.area == 0);
    c = section(&d, 0, -1.0);
    CHECK(c.nloops == 0 && c.area == 0);
    c = section(&d, 0, 0.0); /* through the two other vertical edges: the full diagonal */
    CHECK(c.nloops == 1);
    CHECK_NEAR(c.area, 2.0, 1e-15);
    /* octahedron: planes through 4 vertices (equator) and through 1 vertex (apex) */
    c = section(&o, 2, 0.0);
    CHECK(c.nloops == 1 && c.area == 2.0);
    c = section(&o, 0, 0.0);
    CHECK(c.nloops == 1 && c.area == 2.0);
    c = section(&o, 1, 0.0);
    CHECK(c.nloops == 1 && c.area == 2.0);
    c = section(&o, 2, 1.0);
    CHECK(c.nloops == 0);
    c = section(&o, 2, -1.0);
    CHECK(c.nloops == 0);
    c = section(&o, 2, 0.5);
    CHECK(c.nloops == 1 && c.area == 0.5);
    free_mesh(&d);
    free_mesh(&o);
}

TEST(section_of_sphere_equator_is_the_exact_ring_polygon)
{
    svam_mesh s = sphere(0.25, -0.5, 1.0, 2.0, 48, 24);
    cut c = section(&s, 2, 1.0);
    double z = 0.8, ang = asin(z / 2.0), rr = 2.0 * cos(ang);
    CHECK(c.nloops == 1 && c.neg == 0);
    CHECK_NEAR(c.area, ngon_area(48, 2.0), 1e-12);
    /* a generic plane: between π r'² and its inscribed polygons, within mesh tolerance */
    c = section(&s, 2, 1.0 + z);
    CHECK(c.nloops == 1);
    CHECK(c.area < PI * rr * rr);
    CHECK_NEAR(c.area, PI * rr * rr, 0.02);
    c = section(&s, 0, 0.25);
    CHECK(c.nloops == 1);
    CHECK_NEAR(c.area, PI * 4.0, 0.02);
    c = section(&s, 1, -0.5 + 1.3);
    CHECK(c.nloops == 1);
    CHECK_NEAR(c.area, PI * (4.0 - 1.69), 0.02);
    free_mesh(&s);
}

TEST(section_of_torus_has_outer_ccw_and_hole_cw_loops)
{
    const double R = 3, r = 1, z = 0.4, w = sqrt(r * r - z * z);
    svam_mesh t = torus(R, r, 96, 48);
    cut c = section(&t, 2, z);
    CHECK(c.nloops == 2);
    CHECK(c.pos > 0 && c.neg < 0);
    CHECK_NEAR(c.pos, PI * (R + w) * (R + w), 0.01);
    CHECK_NEAR(c.neg, -PI * (R - w) * (R - w), 0.01);
    CHECK_NEAR(c.area, 4 * PI * R * w, 0.01);
    /* through the axis: two tube discs, both counter-clockwise */
    c = section(&t, 0, 0.0);
    CHECK(c.nloops == 2 && c.neg == 0);
    CHECK_NEAR(c.area, 2 * PI * r * r, 0.01);
    c = section(&t, 1, 0.0);
    CHECK(c.nloops == 2 && c.neg == 0);
    CHECK_NEAR(c.area, 2 * PI * r * r, 0.01);
    c = section(&t, 2, 5.0);
    CHECK(c.nloops == 0 && c.area == 0);
    free_mesh(&t);
}

TEST(section_of_cubes_sharing_an_edge_closes_through_the_shared_edge)
{
    /* [0,1]³ and [1,2]×[1,2]×[0,1] share the vertical edge x = y = 1 (vertices 6, 7):
       its crossing key has two incoming and two outgoing segments */
    svam_mesh a = box(0, 0, 0, 1, 1, 1), b = box(1, 1, 0, 2, 2, 1), m = alloc_mesh(14, 24);
    size_t i;
    cut c;
    memcpy(m.V, a.V, 24 * sizeof(double));
    memcpy(m.V + 24, b.V + 6, 18 * sizeof(double)); /* b's vertices 2..7 */
    memcpy(m.T, a.T, 36 * sizeof(uint32_t));
    for (i = 0; i < 36; i++)
        m.T[36 + i] = b.T[i] == 0 ? 6 : b.T[i] == 1 ? 7 : b.T[i] + 6;
    c = section(&m, 2, 0.5);
    CHECK(c.nloops == 1 || c.nloops == 2);
    CHECK(c.neg == 0 && c.area == 2.0);
    c = section(&m, 0, 1.0); /* through the shared edge: a's face x = 1 (limit from below) */
    CHECK(c.nloops == 1 && c.area == 1.0);
    free_mesh(&a);
    free_mesh(&b);
    free_mesh(&m);
}

TEST(section_refuses_open_soups_and_bad_arguments)
{
    svam_mesh m = box(0, 0, 0, 1, 1, 1), soup = alloc_mesh(36, 12);
    test_alloc ta;
    svam_ctx ctx;
    svam_polygons p;
    size_t i;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 36; i++) {
        memcpy(soup.V + 3 * i, m.V + 3 * m.T[i], 3 * sizeof(double));
        soup.T[i] = (uint32_t)i;
    }
    /* the same coordinates without shared vertices: loops are never joined by position */
    CHECK_STATUS(svam_render_section(&ctx, &soup, 2, 0.5, &p), SVAM_E_BAD_MESH);
    CHECK(p.nloops == 0 && p.P == NULL);
    CHECK(strstr(ctx.message, "edge") != NULL);
    m.nt = 11; /* open: one triangle of the top face missing */
    CHECK_STATUS(svam_render_section(&ctx, &m, 0, 0.5, &p), SVAM_E_BAD_MESH);
    CHECK_STATUS(svam_render_section(&ctx, &m, 2, 0.5, &p), SVAM_OK); /* not crossed */
    CHECK(p.nloops == 1);
    svam_polygons_free(&ctx, &p);
    m.nt = 12;
    CHECK_STATUS(svam_render_section(&ctx, &m, 3, 0.5, &p), SVAM_E_INVALID_ARG);
    CHECK_STATUS(svam_render_section(&ctx, &m, 2, NAN, &p), SVAM_E_INVALID_ARG);
    m.T[5] = 8;
    CHECK_STATUS(svam_render_section(&ctx, &m, 2, 0.5, &p), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "triangle 1") != NULL);
    CHECK_NO_LEAKS(&ta);
    free_mesh(&m);
    free_mesh(&soup);
}

TEST(section_every_allocation_failure_is_clean)
{
    svam_mesh s = sphere(0, 0, 0, 1, 24, 12), t = torus(3, 1, 24, 12);
    svam_render_layer L[2];
    long k;
    int done = 0;
    memset(L, 0, sizeof L);
    L[0].mesh = &s;
    L[1].mesh = &t;
    L[1].outline = 1;
    for (k = 1; !done && k < 1000; k++) {
        test_alloc ta;
        svam_ctx ctx;
        svam_polygons p;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_render_section(&ctx, &t, 2, 0.3, &p);
        if (st == SVAM_OK) {
            done = 1;
            CHECK(p.nloops == 2);
            svam_polygons_free(&ctx, &p);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(p.P == NULL && p.start == NULL && p.nloops == 0);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(done);
    for (k = 1, done = 0; !done && k < 1000; k++) {
        test_alloc ta;
        svam_ctx ctx;
        svam_render_style style;
        uint8_t *rgb;
        uint32_t w, h;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        svam_render_style_init(&style);
        style.width = 64;
        ta.fail_at = k;
        st = svam_render_section_rgb(&ctx, L, 2, 2, 0.3, &style, &rgb, &w, &h);
        if (st == SVAM_OK) {
            done = 1;
            svam_render_rgb_free(&ctx, rgb);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(rgb == NULL && w == 0 && h == 0);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(done);
    free_mesh(&s);
    free_mesh(&t);
}

/* ---- PNG re-read ------------------------------------------------------------------- */

static uint32_t crc32_of(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

static uint8_t *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf = NULL;
    long len;
    if (!f)
        return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (len = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0) {
        buf = (uint8_t *)malloc((size_t)len + 1);
        if (buf && fread(buf, 1, (size_t)len, f) != (size_t)len) {
            free(buf);
            buf = NULL;
        }
        *n = (size_t)len;
    }
    fclose(f);
    return buf;
}

/* Decode our own PNG (8-bit RGB, stored deflate blocks, filter 0), checking every CRC,
 * the zlib header and the Adler-32. Returns the #h×#w×3 pixels or NULL. */
static uint8_t *decode_png(const uint8_t *f, size_t n, uint32_t *w, uint32_t *h)
{
    static const uint8_t sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    uint8_t *z = (uint8_t *)malloc(n), *raw = NULL, *rgb = NULL;
    size_t pos = 8, zn = 0, rn = 0, zp, i;
    uint32_t a = 1, b = 0, row;
    int ok = z && n > 8 && !memcmp(f, sig, 8), end = 0;
    *w = *h = 0;
    while (ok && !end && pos + 12 <= n) {
        uint32_t len = be32(f + pos);
        ok = pos + 12 + (size_t)len <= n;
        if (!ok)
            break;
        ok = crc32_of(f + pos + 4, 4 + (size_t)len) == be32(f + pos + 8 + len);
        CHECK_MSG(ok, "chunk CRC at byte %lu", (unsigned long)pos);
        if (!memcmp(f + pos + 4, "IHDR", 4)) {
            *w = be32(f + pos + 8);
            *h = be32(f + pos + 12);
            ok = ok && f[pos + 16] == 8 && f[pos + 17] == 2;
        } else if (!memcmp(f + pos + 4, "IDAT", 4)) {
            memcpy(z + zn, f + pos + 8, len);
            zn += len;
        } else if (!memcmp(f + pos + 4, "IEND", 4)) {
            end = 1;
        }
        pos += 12 + (size_t)len;
    }
    ok = ok && end && zn >= 6 && (z[0] * 256u + z[1]) % 31 == 0 && (z[0] & 15) == 8;
    raw = ok ? (uint8_t *)malloc((size_t)*h * (1 + 3 * (size_t)*w) + 1) : NULL;
    ok = ok && raw;
    for (zp = 2; ok;) {
        uint8_t hdr = z[zp];
        uint32_t len, nlen;
        ok = (hdr & 6) == 0 && zp + 5 <= zn;
        if (!ok)
            break;
        len = z[zp + 1] | (uint32_t)z[zp + 2] << 8;
        nlen = z[zp + 3] | (uint32_t)z[zp + 4] << 8;
        ok = (len ^ 0xFFFFu) == nlen && zp + 5 + len <= zn &&
             rn + len <= (size_t)*h * (1 + 3 * (size_t)*w);
        if (!ok)
            break;
        memcpy(raw + rn, z + zp + 5, len);
        rn += len;
        zp += 5 + len;
        if (hdr & 1)
            break;
    }
    ok = ok && rn == (size_t)*h * (1 + 3 * (size_t)*w) && zp + 4 <= zn;
    for (i = 0; ok && i < rn; i++) {
        a = (a + raw[i]) % 65521u;
        b = (b + a) % 65521u;
    }
    ok = ok && (b << 16 | a) == be32(z + zp);
    CHECK_MSG(ok, "PNG stream invalid");
    rgb = ok ? (uint8_t *)malloc(3 * (size_t)*w * *h + 1) : NULL;
    for (row = 0; rgb && row < *h; row++) {
        const uint8_t *r = raw + (size_t)row * (1 + 3 * (size_t)*w);
        CHECK(r[0] == 0);
        memcpy(rgb + 3 * (size_t)row * *w, r + 1, 3 * (size_t)*w);
    }
    free(z);
    free(raw);
    return rgb;
}

static size_t count_colour(const uint8_t *rgb, uint32_t w, uint32_t h, uint32_t c)
{
    size_t i, n = 0;
    for (i = 0; i < (size_t)w * h; i++)
        n += rgb[3 * i] == (uint8_t)(c >> 16) && rgb[3 * i + 1] == (uint8_t)(c >> 8) &&
             rgb[3 * i + 2] == (uint8_t)c;
    return n;
}

TEST(png_pixel_counts_match_section_areas)
{
    svam_mesh b1 = box(0, 0, -1, 4, 4, 1), b2 = box(5, 0, -1, 9, 3, 1);
    svam_mesh s = sphere(2, 7, 0, 1.5, 48, 24);
    svam_render_layer L[3];
    svam_render_style style;
    test_alloc ta;
    svam_ctx ctx;
    char path[512];
    uint8_t *file, *rgb, *mem;
    size_t n;
    uint32_t w = 0, h = 0, mw, mh;
    double scale, area[3];
    int i;
    memset(L, 0, sizeof L);
    L[0].mesh = &b1;
    L[0].rgb = SVAM_RENDER_RGB_MATERIAL_1;
    L[1].mesh = &b2;
    L[1].rgb = SVAM_RENDER_RGB_MATERIAL_2;
    L[2].mesh = &s;
    L[2].rgb = SVAM_RENDER_RGB_COMPONENT;
    svam_render_style_init(&style);
    style.width = 500;
    style.height = 450;
    style.margin = 5;
    style.has_view = 1;
    style.view[0] = -0.5;
    style.view[1] = -0.5;
    style.view[2] = 9.5;
    style.view[3] = 9.5;
    scale = 440 / 10.0; /* min((500 - 10) / 10, (450 - 10) / 10) */
    test_ctx_init(&ctx, &ta);
    snprintf(path, sizeof path, "%s/cut.png", test_tmpdir());
    CHECK_STATUS(svam_render_section_png(&ctx, path, L, 3, 2, 0.25, &style), SVAM_OK);
    for (i = 0; i < 3; i++) {
        svam_polygons p;
        CHECK_STATUS(svam_render_section(&ctx, L[i].mesh, 2, 0.25, &p), SVAM_OK);
        area[i] = svam_polygons_area(&p);
        svam_polygons_free(&ctx, &p);
    }
    file = read_file(path, &n);
    CHECK(file != NULL);
    rgb = file ? decode_png(file, n, &w, &h) : NULL;
    CHECK(rgb != NULL);
    CHECK(w == 500 && h == 450);
    if (rgb) {
        size_t c1 = count_colour(rgb, w, h, SVAM_RENDER_RGB_MATERIAL_1);
        size_t c2 = count_colour(rgb, w, h, SVAM_RENDER_RGB_MATERIAL_2);
        size_t c3 = count_colour(rgb, w, h, SVAM_RENDER_RGB_COMPONENT);
        size_t bg = count_colour(rgb, w, h, SVAM_RENDER_RGB_BACKGROUND);
        CHECK(area[0] == 16 && area[1] == 12);
        CHECK_NEAR(c1 / (scale * scale), area[0], 0.02 * area[0]);
        CHECK_NEAR(c2 / (scale * scale), area[1], 0.02 * area[1]);
        CHECK_NEAR(c3 / (scale * scale), area[2], 0.02 * area[2]);
        CHECK(c1 + c2 + c3 + bg == (size_t)w * h);
        /* the same picture in memory, byte for byte */
        CHECK_STATUS(svam_render_section_rgb(&ctx, L, 3, 2, 0.25, &style, &mem, &mw, &mh),
                     SVAM_OK);
        CHECK(mw == w && mh == h && !memcmp(mem, rgb, 3 * (size_t)w * h));
        svam_render_rgb_free(&ctx, mem);
    }
    free(rgb);
    free(file);
    CHECK_NO_LEAKS(&ta);
    free_mesh(&b1);
    free_mesh(&b2);
    free_mesh(&s);
}

TEST(png_even_odd_and_nonzero_fill_agree_on_simple_sections)
{
    svam_mesh t = torus(3, 1, 64, 32);
    svam_render_layer L;
    svam_render_style style;
    test_alloc ta;
    svam_ctx ctx;
    uint8_t *a, *b;
    uint32_t w, h, w2, h2;
    memset(&L, 0, sizeof L);
    L.mesh = &t;
    L.rgb = SVAM_RENDER_RGB_MATERIAL_1;
    test_ctx_init(&ctx, &ta);
    svam_render_style_init(&style);
    style.width = 300;
    CHECK_STATUS(svam_render_section_rgb(&ctx, &L, 1, 2, 0.2, &style, &a, &w, &h), SVAM_OK);
    style.fill_rule = SVAM_RENDER_EVEN_ODD;
    CHECK_STATUS(svam_render_section_rgb(&ctx, &L, 1, 2, 0.2, &style, &b, &w2, &h2), SVAM_OK);
    CHECK(w == 300 && h == 300 && w2 == w && h2 == h); /* square view → square picture */
    CHECK(!memcmp(a, b, 3 * (size_t)w * h));
    /* the hole in the middle stays background */
    CHECK(a[3 * ((size_t)(h / 2) * w + w / 2)] == 0xFF);
    svam_render_rgb_free(&ctx, a);
    svam_render_rgb_free(&ctx, b);
    CHECK_NO_LEAKS(&ta);
    free_mesh(&t);
}

static size_t count_substr(const char *s, const char *sub)
{
    size_t n = 0;
    while ((s = strstr(s, sub)) != NULL) {
        n++;
        s++;
    }
    return n;
}

TEST(svg_has_one_path_per_nonempty_layer_and_is_deterministic)
{
    svam_mesh b1 = box(0, 0, -1, 4, 4, 1), b2 = box(5, 0, 2, 9, 3, 3), t = torus(3, 1, 32, 16);
    svam_render_layer L[3];
    test_alloc ta;
    svam_ctx ctx;
    char p1[512], p2[512];
    uint8_t *f1, *f2;
    size_t n1 = 0, n2 = 0;
    memset(L, 0, sizeof L);
    L[0].mesh = &b1;
    L[0].rgb = SVAM_RENDER_RGB_MATERIAL_1;
    L[0].name = "material_1";
    L[1].mesh = &b2; /* not cut by z = 0 */
    L[1].rgb = SVAM_RENDER_RGB_MATERIAL_2;
    L[2].mesh = &t;
    L[2].outline = 1;
    L[2].rgb = SVAM_RENDER_RGB_OUTLINE;
    test_ctx_init(&ctx, &ta);
    snprintf(p1, sizeof p1, "%s/a.svg", test_tmpdir());
    snprintf(p2, sizeof p2, "%s/b.svg", test_tmpdir());
    CHECK_STATUS(svam_render_section_svg(&ctx, p1, L, 3, 2, 0.0, NULL), SVAM_OK);
    CHECK_STATUS(svam_render_section_svg(&ctx, p2, L, 3, 2, 0.0, NULL), SVAM_OK);
    f1 = read_file(p1, &n1);
    f2 = read_file(p2, &n2);
    CHECK(f1 && f2 && n1 == n2 && !memcmp(f1, f2, n1));
    if (f1) {
        f1[n1] = 0;
        CHECK(count_substr((char *)f1, "<path") == 2);
        CHECK(strstr((char *)f1, "id=\"material_1\"") != NULL);
        CHECK(strstr((char *)f1, "#1f5bd8") != NULL);
        CHECK(strstr((char *)f1, "id=\"layer_3\" fill=\"none\"") != NULL);
        CHECK(count_substr((char *)f1, "Z") == 1 + 2); /* a square, two torus loops */
        CHECK(strstr((char *)f1, "</svg>\n") != NULL);
    }
    L[0].name = "bad name";
    CHECK_STATUS(svam_render_section_svg(&ctx, p1, L, 3, 2, 0.0, NULL), SVAM_E_INVALID_ARG);
    free(f1);
    free(f2);
    CHECK_NO_LEAKS(&ta);
    free_mesh(&b1);
    free_mesh(&b2);
    free_mesh(&t);
}

/* ---- 3MF ----------------------------------------------------------------------------- */

static int have_tool(const char *name)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "command -v %s >/dev/null 2>&1", name);
    return system(cmd) == 0;
}

static int file_has_line_prefix(const char *path, const char *prefix)
{
    FILE *f = fopen(path, "r");
    char line[4096];
    int found = 0;
    size_t n = strlen(prefix);
    if (!f)
        return 0;
    while (!found && fgets(line, sizeof line, f))
        found = !strncmp(line, prefix, n) && (line[n] == '\n' || line[n] == ' ' ||
                                              line[n] == '\r' || line[n] == ';');
    fclose(f);
    return found;
}

TEST(threemf_two_parts_pass_unzip_and_slice_with_both_extruders)
{
    svam_mesh a = box(0, 0, 0, 10, 10, 4), b = box(10, 0, 0, 20, 10, 4);
    svam_3mf_part parts[2];
    test_alloc ta;
    svam_ctx ctx;
    char path[512], gcode[512], cmd[2048];
    memset(parts, 0, sizeof parts);
    parts[0].mesh = &a;
    parts[0].name = "material_1";
    parts[0].extruder = 1;
    parts[0].rgb = SVAM_RENDER_RGB_MATERIAL_1;
    parts[1].mesh = &b;
    parts[1].name = "material_2";
    parts[1].extruder = 2;
    parts[1].rgb = SVAM_RENDER_RGB_MATERIAL_2;
    test_ctx_init(&ctx, &ta);
    snprintf(path, sizeof path, "%s/two.3mf", test_tmpdir());
    snprintf(gcode, sizeof gcode, "%s/two.gcode", test_tmpdir());
    CHECK_STATUS(svam_io_write_3mf(&ctx, path, "svam", parts, 2), SVAM_OK);
    CHECK_NO_LEAKS(&ta);
    if (have_tool("unzip")) {
        snprintf(cmd, sizeof cmd, "unzip -t '%s' >/dev/null", path);
        CHECK(system(cmd) == 0);
    } else {
        printf("skipped: unzip not installed\n");
    }
    if (have_tool("prusa-slicer")) {
        /* two nozzles make a two-extruder printer; the volumes' extruders come from
           Slic3r_PE_model.config */
        remove(gcode);
        snprintf(cmd, sizeof cmd,
                 "timeout 300 prusa-slicer --export-gcode --nozzle-diameter 0.4,0.4 -o '%s' "
                 "'%s' >'%s.log' 2>&1",
                 gcode, path, gcode);
        CHECK(system(cmd) == 0);
        CHECK(file_has_line_prefix(gcode, "T0"));
        CHECK(file_has_line_prefix(gcode, "T1"));
    } else {
        printf("skipped: prusa-slicer not installed\n");
    }
    free_mesh(&a);
    free_mesh(&b);
}

static const test_case cases[] = {
    T(section_of_cube_is_one_ccw_unit_square_on_every_axis),
    T(section_through_cube_faces_is_the_limit_from_below),
    T(section_through_an_edge_or_a_vertex_is_consistent),
    T(section_of_sphere_equator_is_the_exact_ring_polygon),
    T(section_of_torus_has_outer_ccw_and_hole_cw_loops),
    T(section_of_cubes_sharing_an_edge_closes_through_the_shared_edge),
    T(section_refuses_open_soups_and_bad_arguments),
    T(section_every_allocation_failure_is_clean),
    T(png_pixel_counts_match_section_areas),
    T(png_even_odd_and_nonzero_fill_agree_on_simple_sections),
    T(svg_has_one_path_per_nonempty_layer_and_is_deterministic),
    T(threemf_two_parts_pass_unzip_and_slice_with_both_extruders),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
