/* io/threemf_write.c — 3MF writer: one object made of several parts (one per material),
 * each with its own base material and PrusaSlicer extruder, in a store-only zip.
 * Based on: 3MF Core Specification 1.2.3 (3MF Consortium: model, resources, mesh,
 * build items, basematerials), the Open Packaging Conventions (ECMA-376 Part 2:
 * [Content_Types].xml, _rels/.rels), and PrusaSlicer's Metadata/Slic3r_PE_model.config
 * (volumes as triangle ranges of the object, with a per-volume extruder) and
 * Metadata/Slic3r_PE.config (the project's print settings, "; key = value" lines). */
#include "internal.h"
#include <stdint.h>
#include <stdio.h>

typedef struct threemf {
    const char *object_name;
    const svam_3mf_part *parts;
    size_t n;
} threemf;

static const char content_types[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<Types xmlns=\"http://schemas.openxmlformats.org/package/2006/content-types\">\n"
    " <Default Extension=\"rels\" "
    "ContentType=\"application/vnd.openxmlformats-package.relationships+xml\"/>\n"
    " <Default Extension=\"model\" "
    "ContentType=\"application/vnd.ms-package.3dmanufacturing-3dmodel+xml\"/>\n"
    " <Default Extension=\"config\" ContentType=\"text/xml\"/>\n"
    "</Types>\n";

static const char rels[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<Relationships xmlns=\"http://schemas.openxmlformats.org/package/2006/relationships\">\n"
    " <Relationship Target=\"/3D/3dmodel.model\" Id=\"rel0\" "
    "Type=\"http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel\"/>\n"
    "</Relationships>\n";

static svam_status put_static(void *user, svam__sink *s)
{
    return svam__sink_puts(s, (const char *)user);
}

static void part_name(const threemf *m, size_t i, char buf[32], const char **out)
{
    if (m->parts[i].name) {
        *out = m->parts[i].name;
        return;
    }
    snprintf(buf, 32, "part_%zu", i + 1);
    *out = buf;
}

static int part_extruder(const threemf *m, size_t i)
{
    return m->parts[i].extruder > 0 ? m->parts[i].extruder : (int)i + 1;
}

static svam_status vertices(const threemf *m, svam__sink *s)
{
    size_t i, v;
    svam_status st = svam__sink_puts(s, "    <vertices>\n");
    for (i = 0; i < m->n && !st; i++) {
        const svam_mesh *g = m->parts[i].mesh;
        for (v = 0; v < g->nv && !st; v++) {
            st = svam__sink_puts(s, "     <vertex x=\"");
            if (!st)
                st = svam__sink_double(s, g->V[3 * v]);
            if (!st)
                st = svam__sink_puts(s, "\" y=\"");
            if (!st)
                st = svam__sink_double(s, g->V[3 * v + 1]);
            if (!st)
                st = svam__sink_puts(s, "\" z=\"");
            if (!st)
                st = svam__sink_double(s, g->V[3 * v + 2]);
            if (!st)
                st = svam__sink_puts(s, "\"/>\n");
        }
    }
    return st ? st : svam__sink_puts(s, "    </vertices>\n");
}

static svam_status triangles(const threemf *m, svam__sink *s)
{
    size_t i, t, base = 0;
    svam_status st = svam__sink_puts(s, "    <triangles>\n");
    for (i = 0; i < m->n && !st; i++) {
        const svam_mesh *g = m->parts[i].mesh;
        for (t = 0; t < g->nt && !st; t++)
            st = svam__sink_printf(s, "     <triangle v1=\"%zu\" v2=\"%zu\" v3=\"%zu\" pid=\"1\" "
                                      "p1=\"%zu\"/>\n",
                                   base + g->T[3 * t], base + g->T[3 * t + 1],
                                   base + g->T[3 * t + 2], i);
        base += g->nv;
    }
    return st ? st : svam__sink_puts(s, "    </triangles>\n");
}

static svam_status model(void *user, svam__sink *s)
{
    const threemf *m = (const threemf *)user;
    size_t i;
    svam_status st = svam__sink_puts(
        s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
           "<model unit=\"millimeter\" xml:lang=\"en-US\" "
           "xmlns=\"http://schemas.microsoft.com/3dmanufacturing/core/2015/02\" "
           "xmlns:slic3rpe=\"http://schemas.slic3r.org/3mf/2017/06\">\n"
           " <metadata name=\"slic3rpe:Version3mf\">1</metadata>\n"
           " <metadata name=\"Application\">svam " SVAM_VERSION_STRING "</metadata>\n"
           " <resources>\n  <basematerials id=\"1\">\n");
    for (i = 0; i < m->n && !st; i++) {
        char buf[32];
        const char *name;
        part_name(m, i, buf, &name);
        st = svam__sink_puts(s, "   <base name=\"");
        if (!st)
            st = svam__sink_xml_text(s, name);
        if (!st)
            st = svam__sink_printf(s, "\" displaycolor=\"#%06lXFF\"/>\n",
                                   (unsigned long)(m->parts[i].rgb & 0xFFFFFFu));
    }
    if (!st)
        st = svam__sink_puts(s, "  </basematerials>\n  <object id=\"2\" type=\"model\" name=\"");
    if (!st)
        st = svam__sink_xml_text(s, m->object_name);
    if (!st)
        st = svam__sink_puts(s, "\" pid=\"1\" pindex=\"0\">\n   <mesh>\n");
    if (!st)
        st = vertices(m, s);
    if (!st)
        st = triangles(m, s);
    if (!st)
        st = svam__sink_puts(s, "   </mesh>\n  </object>\n </resources>\n <build>\n"
                                "  <item objectid=\"2\" transform=\"1 0 0 0 1 0 0 0 1 0 0 0\" "
                                "printable=\"1\"/>\n </build>\n</model>\n");
    return st;
}

static svam_status config(void *user, svam__sink *s)
{
    const threemf *m = (const threemf *)user;
    size_t i, first = 0;
    svam_status st = svam__sink_puts(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<config>\n"
                                        " <object id=\"2\" instances_count=\"1\">\n"
                                        "  <metadata type=\"object\" key=\"name\" value=\"");
    if (!st)
        st = svam__sink_xml_text(s, m->object_name);
    if (!st)
        st = svam__sink_puts(s, "\"/>\n");
    for (i = 0; i < m->n && !st; i++) {
        char buf[32];
        const char *name;
        size_t nt = m->parts[i].mesh->nt;
        part_name(m, i, buf, &name);
        st = svam__sink_printf(s, "  <volume firstid=\"%zu\" lastid=\"%zu\">\n"
                                  "   <metadata type=\"volume\" key=\"name\" value=\"",
                               first, first + nt - 1);
        if (!st)
            st = svam__sink_xml_text(s, name);
        if (!st)
            st = svam__sink_printf(s, "\"/>\n"
                                      "   <metadata type=\"volume\" key=\"volume_type\" "
                                      "value=\"ModelPart\"/>\n"
                                      "   <metadata type=\"volume\" key=\"extruder\" "
                                      "value=\"%d\"/>\n  </volume>\n",
                                   part_extruder(m, i));
        first += nt;
    }
    return st ? st : svam__sink_puts(s, " </object>\n</config>\n");
}

/* The project settings a PrusaSlicer project carries: without them PrusaSlicer takes
 * its default single-extruder printer and prints every volume with T0, whatever their
 * extruder says. The number of extruders is the length of the per-extruder vectors
 * (nozzle_diameter first); the colours are the parts' display colours; a wipe tower primes each
 * extruder after a tool change (PrusaSlicer requires relative E distances for it). Only keys whose
 * defaults would be wrong are written: PrusaSlicer fills in the rest. */
static int extruder_count(const threemf *m)
{
    size_t i;
    int n = 1;
    for (i = 0; i < m->n; i++)
        if (part_extruder(m, i) > n)
            n = part_extruder(m, i);
    return n;
}

/* The colour of the first part on extruder e (1-based), grey if none. */
static unsigned long extruder_rgb(const threemf *m, int e)
{
    size_t i;
    for (i = 0; i < m->n; i++)
        if (part_extruder(m, i) == e)
            return (unsigned long)(m->parts[i].rgb & 0xFFFFFFu);
    return 0x808080ul;
}

static svam_status per_extruder(const threemf *m, svam__sink *s, const char *key,
                                const char *value, int colour)
{
    int e, n = extruder_count(m);
    svam_status st = svam__sink_printf(s, "; %s = ", key);
    for (e = 1; e <= n && !st; e++) {
        if (colour)
            st = svam__sink_printf(s, "%s\"#%06lX\"", e > 1 ? ";" : "", extruder_rgb(m, e));
        else
            st = svam__sink_printf(s, "%s%s", e > 1 ? "," : "", value);
    }
    return st ? st : svam__sink_puts(s, "\n");
}

static svam_status print_config(void *user, svam__sink *s)
{
    const threemf *m = (const threemf *)user;
    svam_status st = svam__sink_puts(s, "; generated by svam " SVAM_VERSION_STRING "\n\n"
                                        "; printer_technology = FFF\n");
    if (!st)
        st = per_extruder(m, s, "nozzle_diameter", "0.4", 0);
    if (!st)
        st = per_extruder(m, s, "extruder_colour", NULL, 1);
    if (!st)
        st = per_extruder(m, s, "filament_colour", NULL, 1);
    if (!st && extruder_count(m) > 1)
        st = svam__sink_puts(s, "; use_relative_e_distances = 1\n; wipe_tower = 1\n");
    return st;
}

static svam_status check(svam_ctx *ctx, const char *path, const threemf *m)
{
    size_t i, nv = 0;
    if (m->n == 0 || !m->parts)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: a 3MF needs at least one part", path);
    for (i = 0; i < m->n; i++) {
        const svam_mesh *g = m->parts[i].mesh;
        svam_status s;
        char what[48];
        if (!g || g->nt == 0)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: part %zu has no triangles", path, i);
        snprintf(what, sizeof what, "part %zu triangle", i);
        if ((s = svam__check_cells(ctx, path, g->V, g->nv, g->T, g->nt, 3, what)))
            return s;
        nv += g->nv;
    }
    if (nv > UINT32_MAX)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: too many vertices for 3MF", path);
    return SVAM_OK;
}

svam_status svam_io_write_3mf_to(svam_io_writer *w, const char *object_name,
                                 const svam_3mf_part *parts, size_t n_parts)
{
    svam_ctx *ctx = svam__writer_ctx(w);
    threemf m;
    svam__zip z;
    svam_status s;
    m.object_name = object_name ? object_name : "svam";
    m.parts = parts;
    m.n = n_parts;
    if ((s = check(ctx, svam_io_writer_path(w), &m)))
        return s;
    svam__zip_init(&z, w);
    s = svam__zip_add(&z, "[Content_Types].xml", put_static, (void *)content_types);
    if (!s)
        s = svam__zip_add(&z, "_rels/.rels", put_static, (void *)rels);
    if (!s)
        s = svam__zip_add(&z, "3D/3dmodel.model", model, &m);
    if (!s)
        s = svam__zip_add(&z, "Metadata/Slic3r_PE_model.config", config, &m);
    if (!s)
        s = svam__zip_add(&z, "Metadata/Slic3r_PE.config", print_config, &m);
    if (!s)
        s = svam__zip_finish(&z);
    svam__zip_free(&z);
    return s;
}

svam_status svam_io_write_3mf(svam_ctx *ctx, const char *path, const char *object_name,
                              const svam_3mf_part *parts, size_t n_parts)
{
    svam_io_txn *t;
    svam_io_writer *w;
    threemf m;
    svam_status s;
    m.object_name = object_name;
    m.parts = parts;
    m.n = n_parts;
    if ((s = check(ctx, path ? path : "(null)", &m)) || (s = svam_io_txn_begin(ctx, NULL, &t)))
        return s;
    if ((s = svam_io_txn_add(t, path, &w)) ||
        (s = svam_io_write_3mf_to(w, object_name, parts, n_parts))) {
        svam_io_txn_abort(t);
        return s;
    }
    return svam_io_txn_commit(t);
}
