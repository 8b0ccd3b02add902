/* svam/io.h — reading and writing meshes (STL binary/ASCII, OBJ, reading VRML 2.0; writing
 * also legacy VTK,
 * two-material 3MF and PNG pictures), and all-or-nothing file writing (one file or a
 * transaction of several).
 *
 * Reading
 *   svam_io_read_mesh(ctx, "part.stl", NULL, &mesh) reads a whole file; the format is
 *   found from the content (and the extension when the content is ambiguous):
 *     - binary STL when the file size is exactly 84 + 50 × (the header's triangle
 *       count), whatever the header says ("solid ..." headers are common in binary files);
 *     - ASCII STL when it does not match that size, has no NUL byte and starts with
 *       the keyword `solid`; several `solid ... endsolid` blocks are concatenated;
 *     - OBJ when the extension is .obj, or when the text starts with an OBJ statement;
 *     - VRML 2.0 when the extension is .wrl or the file starts with "#VRML".
 *   STL vertices are NOT welded (triangle t uses vertices 3t, 3t+1, 3t+2: the mesh core
 *   welds them); OBJ keeps its own indexing (polygons are fan-split: (0,k,k+1)).
 *   A file with no triangle at all is an error (SVAM_E_PARSE, "no triangles").
 *
 *   ASCII STL: keywords in any case, any whitespace (CRLF too) between tokens; each
 *   facet must be exactly  facet normal n n n / outer loop / vertex x y z ×3 / endloop /
 *   endfacet.  Normals are checked to be numbers (nan/inf tolerated) and ignored.
 *   OBJ: `v x y z [w | r g b]`, `f` with corners v, v/vt, v//vn, v/vt/vn; indices
 *   1-based or negative (relative to the elements defined so far); a corner must refer
 *   to a v/vt/vn already defined (forward references are errors); `vt vn vp g o s
 *   usemtl mtllib l p` and the free-form statements are accepted and ignored; '#'
 *   comments anywhere; '\' at the end of a line continues it; CRLF; any other
 *   statement is an error (a text file that is not OBJ is refused, not ignored).
 *   VRML 2.0 (VRML97, e.g. the KiCad 3D models): the first line must start with
 *   "#VRML V2.0 utf8" (VRML 1.0 is SVAM_E_UNSUPPORTED). Every IndexedFaceSet (coord
 *   Coordinate { point [...] }, coordIndex [...] with -1 ending each polygon, the last
 *   one optionally) under Transform / Group / Anchor / Collision / Shape nodes becomes
 *   triangles (a Switch contributes its whichChoice child only), placed by the enclosing
 *   Transforms (translation, rotation, scale,
 *   scaleOrientation, center); DEF / USE share nodes (a USE must follow its DEF's
 *   end); ccw FALSE and mirroring Transforms flip the triangles so that orientation is
 *   kept. Polygons of more than 3 corners are fan-split and must be convex (every
 *   corner and every fan triangle turning one way), else SVAM_E_PARSE; convex FALSE
 *   with such polygons is SVAM_E_UNSUPPORTED. Nodes without surfaces (Appearance,
 *   Material, lights, IndexedLineSet, ...) are parsed and ignored; geometry that is not
 *   an IndexedFaceSet (Box, Sphere, Cylinder, Cone, Extrusion, ElevationGrid, Text,
 *   Inline, LOD, Billboard, PROTO) is SVAM_E_UNSUPPORTED rather than dropped;
 *   an unknown node or a field its node does not have is SVAM_E_PARSE. Coordinates
 *   are kept in the file's units (KiCad writes 0.1 inch: scale by 2.54 for mm).
 *   Vertices are not welded (a soup, like STL). Nesting deeper than 100 nodes or a
 *   graph expanding into more than 2^24 node instances is SVAM_E_LIMIT.
 *   Binary STL: the normal and attribute bytes are ignored; NaN/Inf coordinates are
 *   errors naming the triangle and vertex.
 *   Progress: ctx->progress is called with stage "read" every 2^16 triangles / lines;
 *   a nonzero return stops the read (SVAM_E_CANCELLED, nothing leaked).
 *
 *   On failure the output mesh stays zeroed, nothing is leaked, and ctx->message names
 *   the file, the line (text formats) or the triangle (binary STL, 0-based), and the
 *   defect, e.g.
 *     "part.obj: line 12: vertex index 0 is invalid (OBJ indices start at 1)"
 *     "part.stl: truncated binary STL: header says 12 triangles (684 bytes), file has 600"
 *   Statuses: SVAM_E_IO (cannot open/read, a directory), SVAM_E_PARSE (not a valid mesh
 *   file), SVAM_E_LIMIT (larger than the limits in svam_read_options), SVAM_E_UNSUPPORTED
 *   (a zip/3MF), SVAM_E_CANCELLED, SVAM_E_NOMEM.
 *
 * Numbers
 *   Reading and writing never depend on the C locale: a decimal point is always '.'.
 *   Numbers are parsed with the C library's strtod after the token has been checked
 *   against the plain decimal grammar  [+-] digits [. digits] [(e|E) [+-] digits]
 *   (so hex floats, "nan" and "inf" are refused); the token's '.' is translated to the
 *   locale's decimal point first, so strtod's exact rounding holds in any locale.
 *   Written coordinates use "%.17g" (again with '.'), which round-trips exactly.
 *
 * Writing
 *   Every writer writes into a temporary file "<path>.tmp-<pid>-<n>" in the target's
 *   directory, fsyncs it and renames it over <path> only when everything was written:
 *   a failed or interrupted write leaves an earlier file of that name untouched and no
 *   temporary behind. A target that exists and is not a regular file (/dev/stdout,
 *   /dev/full, a FIFO) is written directly, without that guarantee. A symbolic link
 *   as the target is replaced by the new file (the file it pointed to is untouched).
 *   An existing target keeps its permission bits; a new one gets 0666 & ~umask.
 *   Written bytes are deterministic (no dates, no names of the machine).
 */
#ifndef SVAM_IO_H
#define SVAM_IO_H

#include "svam/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum svam_mesh_format {
    SVAM_FORMAT_AUTO = 0,     /* reading: by content and extension; writing: by extension */
    SVAM_FORMAT_STL_BINARY,
    SVAM_FORMAT_STL_ASCII,
    SVAM_FORMAT_OBJ,
    SVAM_FORMAT_3MF,          /* writing only: one object of one part (svam_io_write_3mf
                                 for several); reading a zip/3MF is SVAM_E_UNSUPPORTED */
    SVAM_FORMAT_VRML          /* reading only: VRML 2.0 (.wrl), see above */
} svam_mesh_format;

#define SVAM_IO_DEFAULT_MAX_TRIANGLES ((size_t)50000000)

typedef struct svam_read_options {
    size_t struct_size;       /* = sizeof(svam_read_options); set by svam_read_options_init */
    size_t max_triangles;     /* 0 = SVAM_IO_DEFAULT_MAX_TRIANGLES; more is SVAM_E_LIMIT
                                 (after fan-splitting OBJ polygons) */
    size_t max_file_bytes;    /* 0 = default: 8 GiB (SIZE_MAX/2 on 32-bit); more is
                                 SVAM_E_LIMIT before anything is read */
    size_t max_vertices;      /* OBJ vertices; 0 = default 3 × max_triangles (at most
                                 UINT32_MAX); more is SVAM_E_LIMIT */
    svam_mesh_format format;  /* AUTO = detect (see above); a fixed format is parsed as
                                 that format only (STL_BINARY then needs the exact size) */
} svam_read_options;

/* Defaults: all limits 0 (= built-in defaults), format AUTO. */
void svam_read_options_init(svam_read_options *o);

/* Read a mesh file. opt may be NULL (defaults). out: V #nv×3 doubles, T #nt×3 uint32,
 * allocated with ctx's allocator, owned by the caller (svam_mesh_free). */
svam_status svam_io_read_mesh(svam_ctx *ctx, const char *path, const svam_read_options *opt,
                              svam_mesh *out);

/* Read a mesh from memory (size bytes at data; not modified, not retained).
 * name_for_messages: used in messages and, with fmt == AUTO, its extension helps
 * detection (may be NULL: "<memory>"). fmt overrides opt->format unless it is AUTO. */
svam_status svam_io_read_mesh_memory(svam_ctx *ctx, const void *data, size_t size,
                                     const char *name_for_messages, svam_mesh_format fmt,
                                     const svam_read_options *opt, svam_mesh *out);

/* ---- all-or-nothing writing ------------------------------------------------------- */

/* Where the bytes go: tests replace these to inject failures. NULL members = POSIX
 * write(2) / rename(2). write_fn returns the number of bytes written (possibly fewer
 * than n) or -1 with errno set; rename_fn returns 0 or -1 with errno set. */
typedef struct svam_io_hooks {
    long (*write_fn)(void *user, int fd, const void *buf, size_t n);
    int (*rename_fn)(void *user, const char *from, const char *to);
    void *user;
} svam_io_hooks;

/* A transaction: several files written into temporaries, committed together.
 *
 *   svam_io_txn *t; svam_io_writer *a, *b;
 *   st = svam_io_txn_begin(ctx, NULL, &t);
 *   if (!st) st = svam_io_txn_add(t, "out/material_1.stl", &a);
 *   if (!st) st = svam_io_write_mesh_to(a, &m1, SVAM_FORMAT_STL_BINARY);
 *   if (!st) st = svam_io_txn_add(t, "out/report.json", &b);
 *   if (!st) st = svam_io_puts(b, "{...}");
 *   st = st ? (svam_io_txn_abort(t), st) : svam_io_txn_commit(t);
 *
 * Commit flushes and fsyncs every temporary, then renames them into place one by one;
 * if a rename fails, the files already renamed are put back as they were (earlier
 * files are kept as hard-linked backups until the end) and every temporary is removed.
 * Either all targets are replaced or none is (barring a crash during the renames, or
 * a file system without hard links, where earlier files cannot be put back).
 * Writers belong to the transaction: they become invalid after commit/abort.
 * Errors are sticky: after a failed write every later write and the commit return
 * the first failure's status (its message stays in ctx->message).
 * ctx must outlive the transaction; hooks is copied (NULL = POSIX calls). */
typedef struct svam_io_txn svam_io_txn;
typedef struct svam_io_writer svam_io_writer;

svam_status svam_io_txn_begin(svam_ctx *ctx, const svam_io_hooks *hooks, svam_io_txn **out);
/* Create the temporary for path: SVAM_E_IO if its directory is missing or not
 * writable or path is a directory; SVAM_E_INVALID_ARG if path was already added to
 * this transaction. *out is NULL on failure. */
svam_status svam_io_txn_add(svam_io_txn *t, const char *path, svam_io_writer **out);
/* Commit (see above) and free t, whatever the outcome. */
svam_status svam_io_txn_commit(svam_io_txn *t);
/* Remove every temporary and free t. NULL-safe. */
void svam_io_txn_abort(svam_io_txn *t);

/* Append bytes to a writer (buffered). */
svam_status svam_io_write(svam_io_writer *w, const void *data, size_t n);
svam_status svam_io_puts(svam_io_writer *w, const char *s);
/* printf-style; numbers printed with %f/%g/%e follow the C locale: for coordinates use
 * svam_io_put_double, which always writes '.'. */
svam_status svam_io_printf(svam_io_writer *w, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* x as "%.17g" with '.' as the decimal point (round-trips exactly). */
svam_status svam_io_put_double(svam_io_writer *w, double x);
/* The target path the writer was added with. */
const char *svam_io_writer_path(const svam_io_writer *w);

/* ---- mesh writers ------------------------------------------------------------------ */

/* Write m to path atomically. fmt AUTO: ".stl" → binary STL, ".obj" → OBJ, ".3mf" → 3MF
 * (extension case-insensitive; anything else is SVAM_E_INVALID_ARG).
 *   binary STL: 80-byte header "svam binary STL" (never starting with "solid"),
 *     float32 little-endian coordinates, unit normals from the right-hand rule (0 for
 *     degenerate triangles), attribute 0. Coordinates beyond float range are refused.
 *   ASCII STL: "solid svam" ... "endsolid svam", coordinates "%.17g".
 *   OBJ: "v x y z" lines ("%.17g"), then "f a b c" (1-based).
 *   3MF: as svam_io_write_3mf with one part named "mesh", extruder 1, grey. 
 * The mesh is checked first: every index < nv, every coordinate finite
 * (SVAM_E_INVALID_ARG naming the triangle/vertex), nt and nv < 2^32. */
svam_status svam_io_write_mesh(svam_ctx *ctx, const char *path, const svam_mesh *m,
                               svam_mesh_format fmt);
/* The same into an open writer (fmt AUTO = by the writer's path). */
svam_status svam_io_write_mesh_to(svam_io_writer *w, const svam_mesh *m, svam_mesh_format fmt);

/* ---- legacy VTK (for ParaView) ----------------------------------------------------- */

/* One named array on the points or the cells of a tet mesh.
 *   values: #n×components doubles (n = nv for point data, nt for cell data), borrowed.
 *   components: 1 (SCALARS) or 3 (VECTORS).
 *   name: letters, digits, '_' , '-' or '.' only (VTK names cannot contain blanks). */
typedef struct svam_vtk_field {
    const char *name;
    const double *values;
    int components;
} svam_vtk_field;

/* Write m as a legacy ASCII VTK unstructured grid of tetrahedra (VTK_TETRA = 10):
 * POINTS, CELLS, CELL_TYPES, then POINT_DATA with point_fields and CELL_DATA with
 * cell_fields, plus an int SCALARS "region" cell array when m->region is not NULL.
 * Checked first like svam_io_write_mesh (indices, finite coordinates, field names and
 * component counts). Atomic as above. */
svam_status svam_io_write_vtk(svam_ctx *ctx, const char *path, const svam_tetmesh *m,
                              const svam_vtk_field *point_fields, size_t n_point_fields,
                              const svam_vtk_field *cell_fields, size_t n_cell_fields);
svam_status svam_io_write_vtk_to(svam_io_writer *w, const svam_tetmesh *m,
                                 const svam_vtk_field *point_fields, size_t n_point_fields,
                                 const svam_vtk_field *cell_fields, size_t n_cell_fields);

/* ---- 3MF for slicers ----------------------------------------------------------------- */

/* One part of a multi-material object. */
typedef struct svam_3mf_part {
    const svam_mesh *mesh;  /* borrowed; coordinates in millimetres, placed as they are */
    const char *name;       /* the part's name in the slicer; NULL = "part_<i+1>" */
    int extruder;           /* 1-based PrusaSlicer extruder; 0 = i+1 */
    uint32_t rgb;           /* display colour 0xRRGGBB of the part's base material */
} svam_3mf_part;

/* Write ONE object made of n_parts parts (e.g. material_1, material_2, components) as a
 * 3MF package, so that a multi-extruder printer prints every part in place:
 *   3D/3dmodel.model: one <object> holding every part's vertices and triangles (in part
 *     order; coordinates baked in, "%.17g"), an identity build transform, and a
 *     <basematerials> group with one base per part (triangles of part i use base i);
 *   Metadata/Slic3r_PE_model.config: PrusaSlicer's volumes, part i = its triangle range
 *     [first_i, last_i] with its name and extruder;
 *   Metadata/Slic3r_PE.config: the project's printer, with as many extruders as the
 *     largest part extruder (nozzle_diameter 0.4 each, extruder and filament colours from
 *     the parts, a wipe tower), so that PrusaSlicer, opening the file or slicing it with
 *     no options, prints each part with its own extruder (T0, T1, ...);
 *   [Content_Types].xml and _rels/.rels of the Open Packaging Conventions.
 * The zip is store-only with CRC-32 and a fixed 1980-01-01 timestamp: byte-reproducible.
 * object_name NULL = "svam". Each part needs at least one triangle; checked like
 * svam_io_write_mesh. Entries beyond 4 GiB are SVAM_E_LIMIT (no zip64). Atomic. */
svam_status svam_io_write_3mf(svam_ctx *ctx, const char *path, const char *object_name,
                              const svam_3mf_part *parts, size_t n_parts);
svam_status svam_io_write_3mf_to(svam_io_writer *w, const char *object_name,
                                 const svam_3mf_part *parts, size_t n_parts);

/* ---- PNG ---------------------------------------------------------------------------- */

/* Write an 8-bit RGB image: rgb is #height×#width×3 bytes, row-major from the top row,
 * borrowed. Uncompressed (stored deflate blocks, zlib Adler-32, chunk CRC-32), so the
 * file is about 3·width·height bytes; deterministic. Atomic. */
svam_status svam_io_write_png(svam_ctx *ctx, const char *path, uint32_t width, uint32_t height,
                              const uint8_t *rgb);
svam_status svam_io_write_png_to(svam_io_writer *w, uint32_t width, uint32_t height,
                                 const uint8_t *rgb);

#ifdef __cplusplus
}
#endif
#endif
