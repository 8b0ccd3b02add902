/* io/mesh_write.c — binary STL, ASCII STL and OBJ writers (deterministic bytes).
 * Based on: the STL format (3D Systems, 1989) and Wavefront OBJ; "%.17g" prints the
 * shortest-safe decimal that reads back to the same double (IEEE 754 §5.12.2). */
#include "internal.h"
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>

svam_status svam__check_cells(svam_ctx *ctx, const char *path, const double *V, size_t nv,
                              const uint32_t *C, size_t nc, int corners, const char *cell)
{
    size_t i;
    if (nv > UINT32_MAX || nc > UINT32_MAX)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: too many vertices or %ss for 32 bits",
                          path, cell);
    if ((nv && !V) || (nc && !C))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: NULL mesh arrays", path);
    for (i = 0; i < 3 * nv; i++)
        if (!isfinite(V[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "%s: vertex %zu has a non-finite coordinate (%s)", path, i / 3,
                              isnan(V[i]) ? "NaN" : "Inf");
    for (i = 0; i < (size_t)corners * nc; i++)
        if (C[i] >= nv)
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "%s: %s %zu references vertex %lu but the mesh has %zu vertices",
                              path, cell, i / (size_t)corners, (unsigned long)C[i], nv);
    return SVAM_OK;
}

static void put_le32(unsigned char *p, uint32_t u)
{
    p[0] = (unsigned char)(u & 0xff);
    p[1] = (unsigned char)(u >> 8 & 0xff);
    p[2] = (unsigned char)(u >> 16 & 0xff);
    p[3] = (unsigned char)(u >> 24 & 0xff);
}

static void put_float(unsigned char *p, double x)
{
    float f = (float)x;
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    put_le32(p, u);
}

/* Unit normal of triangle t by the right-hand rule; zero when degenerate. */
static void triangle_normal(const svam_mesh *m, size_t t, double n[3])
{
    const double *a = m->V + 3 * (size_t)m->T[3 * t], *b = m->V + 3 * (size_t)m->T[3 * t + 1],
                 *c = m->V + 3 * (size_t)m->T[3 * t + 2];
    double len;
    int k;
    svam__tri_cross(a, b, c, n);
    len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (k = 0; k < 3; k++)
        n[k] = (len > 0 && isfinite(len)) ? n[k] / len : 0.0;
}

static svam_status write_stl_binary(svam_io_writer *w, svam_ctx *ctx, const svam_mesh *m)
{
    unsigned char head[84], rec[50];
    size_t t, i;
    svam_status s;
    for (i = 0; i < 3 * m->nv; i++)
        if (fabs(m->V[i]) > FLT_MAX)
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "%s: vertex %zu: coordinate %g is beyond the float range of "
                              "binary STL",
                              svam_io_writer_path(w), i / 3, m->V[i]);
    memset(head, 0, sizeof head);
    memcpy(head, "svam binary STL", 15);
    put_le32(head + 80, (uint32_t)m->nt);
    if ((s = svam_io_write(w, head, sizeof head)))
        return s;
    memset(rec, 0, sizeof rec);
    for (t = 0; t < m->nt; t++) {
        double n[3];
        int k, c;
        triangle_normal(m, t, n);
        for (k = 0; k < 3; k++)
            put_float(rec + 4 * k, n[k]);
        for (c = 0; c < 3; c++)
            for (k = 0; k < 3; k++)
                put_float(rec + 12 + 12 * c + 4 * k,
                          m->V[3 * (size_t)m->T[3 * t + (size_t)c] + (size_t)k]);
        if ((s = svam_io_write(w, rec, sizeof rec)))
            return s;
    }
    return SVAM_OK;
}

/* "<prefix>x y z\n" with exact round-trip numbers. */
static svam_status put_xyz(svam_io_writer *w, const char *prefix, const double *x)
{
    char line[128];
    size_t n = strlen(prefix);
    int k;
    memcpy(line, prefix, n);
    for (k = 0; k < 3; k++) {
        if (k)
            line[n++] = ' ';
        n += (size_t)svam__format_double(line + n, x[k]);
    }
    line[n++] = '\n';
    return svam_io_write(w, line, n);
}

/* Every vertex's "x y z\n" formatted once: a vertex is shared by ~6 triangles and
 * exact "%.17g" formatting is the writer's cost. text holds them back to back;
 * at[i] is where vertex i starts (at[nv] = end). */
typedef struct vertex_text {
    char *text;
    size_t *at;
} vertex_text;

static svam_status format_vertices(svam_ctx *ctx, const svam_mesh *m, vertex_text *vt)
{
    size_t i, len = 0;
    vt->at = (size_t *)svam__malloc_array(ctx, m->nv + 1, sizeof *vt->at);
    vt->text = (char *)svam__malloc_array(ctx, m->nv, 3 * 25 + 1);
    if (!vt->at || !vt->text) {
        svam__free(ctx, vt->at);
        svam__free(ctx, vt->text);
        return svam__nomem(ctx, "formatted vertices");
    }
    for (i = 0; i < m->nv; i++) {
        int k;
        vt->at[i] = len;
        for (k = 0; k < 3; k++) {
            len += (size_t)svam__format_double(vt->text + len, m->V[3 * i + (size_t)k]);
            vt->text[len++] = k < 2 ? ' ' : '\n';
        }
    }
    vt->at[m->nv] = len;
    return SVAM_OK;
}

static svam_status write_stl_ascii(svam_io_writer *w, svam_ctx *ctx, const svam_mesh *m)
{
    vertex_text vt;
    size_t t;
    svam_status s;
    if ((s = format_vertices(ctx, m, &vt)))
        return s;
    s = svam_io_puts(w, "solid svam\n");
    for (t = 0; t < m->nt && !s; t++) {
        double n[3];
        int c;
        triangle_normal(m, t, n);
        s = put_xyz(w, "  facet normal ", n);
        if (!s)
            s = svam_io_puts(w, "    outer loop\n");
        for (c = 0; c < 3 && !s; c++) {
            size_t v = m->T[3 * t + (size_t)c];
            s = svam_io_write(w, "      vertex ", 13);
            if (!s)
                s = svam_io_write(w, vt.text + vt.at[v], vt.at[v + 1] - vt.at[v]);
        }
        if (!s)
            s = svam_io_puts(w, "    endloop\n  endfacet\n");
    }
    svam__free(ctx, vt.at);
    svam__free(ctx, vt.text);
    return s ? s : svam_io_puts(w, "endsolid svam\n");
}

static svam_status write_obj(svam_io_writer *w, const svam_mesh *m)
{
    size_t i;
    svam_status s;
    if ((s = svam_io_printf(w, "# svam mesh: %zu vertices, %zu triangles\n", m->nv, m->nt)))
        return s;
    for (i = 0; i < m->nv; i++)
        if ((s = put_xyz(w, "v ", m->V + 3 * i)))
            return s;
    for (i = 0; i < m->nt; i++)
        if ((s = svam_io_printf(w, "f %lu %lu %lu\n", (unsigned long)m->T[3 * i] + 1,
                                (unsigned long)m->T[3 * i + 1] + 1,
                                (unsigned long)m->T[3 * i + 2] + 1)))
            return s;
    return SVAM_OK;
}

static svam_status format_from_path(svam_ctx *ctx, const char *path, svam_mesh_format *fmt)
{
    if (*fmt != SVAM_FORMAT_AUTO)
        return SVAM_OK;
    if (svam__has_extension(path, ".stl"))
        *fmt = SVAM_FORMAT_STL_BINARY;
    else if (svam__has_extension(path, ".obj"))
        *fmt = SVAM_FORMAT_OBJ;
    else if (svam__has_extension(path, ".3mf"))
        *fmt = SVAM_FORMAT_3MF;
    else
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "%s: cannot tell the mesh format from the extension (use .stl, .obj "
                          "or .3mf)",
                          path ? path : "(null)");
    return SVAM_OK;
}

svam_status svam_io_write_mesh_to(svam_io_writer *w, const svam_mesh *m, svam_mesh_format fmt)
{
    svam_ctx *ctx = svam__writer_ctx(w);
    const char *path = svam_io_writer_path(w);
    svam_status s;
    if ((s = format_from_path(ctx, path, &fmt)))
        return s;
    if ((s = svam__check_cells(ctx, path, m->V, m->nv, m->T, m->nt, 3, "triangle")))
        return s;
    switch (fmt) {
    case SVAM_FORMAT_STL_BINARY: return write_stl_binary(w, ctx, m);
    case SVAM_FORMAT_STL_ASCII: return write_stl_ascii(w, ctx, m);
    case SVAM_FORMAT_OBJ: return write_obj(w, m);
    case SVAM_FORMAT_3MF: {
        svam_3mf_part part;
        part.mesh = m;
        part.name = "mesh";
        part.extruder = 1;
        part.rgb = 0xB0B0B0;
        return svam_io_write_3mf_to(w, NULL, &part, 1);
    }
    default: break;
    }
    return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: unknown mesh format %d", path, (int)fmt);
}

svam_status svam_io_write_mesh(svam_ctx *ctx, const char *path, const svam_mesh *m,
                               svam_mesh_format fmt)
{
    svam_io_txn *t;
    svam_io_writer *w;
    svam_status s;
    if ((s = format_from_path(ctx, path, &fmt)))
        return s;
    if ((s = svam__check_cells(ctx, path, m->V, m->nv, m->T, m->nt, 3, "triangle")))
        return s;
    if ((s = svam_io_txn_begin(ctx, NULL, &t)))
        return s;
    if ((s = svam_io_txn_add(t, path, &w)) || (s = svam_io_write_mesh_to(w, m, fmt))) {
        svam_io_txn_abort(t);
        return s;
    }
    return svam_io_txn_commit(t);
}
