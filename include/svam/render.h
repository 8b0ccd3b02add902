/* svam/render.h — exact plane sections of closed triangle meshes, and pictures of them
 * (SVG and PNG) for looking at the layers of a generated SVAM.
 *
 * Sections
 *   svam_render_section(ctx, &mesh, 2, 0.0, &poly) cuts a closed, consistently oriented
 *   (outward), WELDED triangle mesh with the plane z = 0 and returns the closed polygons
 *   of the cut. The loops are assembled by exact identity, never by comparing
 *   coordinates: an intersection point is keyed by the mesh edge it lies on (or by the
 *   mesh vertex, when that vertex lies exactly on the plane), so the mesh must share
 *   vertex indices between neighbouring triangles (weld STL soups first, e.g.
 *   svam_mesh_repair with SVAM_REPAIR_WELD).
 *
 *   Vertices exactly on the plane follow one symbolic rule: a vertex whose coordinate
 *   equals value counts as ABOVE the plane. The result is therefore the limit of the
 *   sections at value − ε as ε → 0: a face lying in the plane belongs to the section
 *   only when the solid is below it (a unit cube [0,1]³ cut at z = 1 gives the full
 *   square, cut at z = 0 gives nothing), and a plane through an edge or a vertex gives
 *   the section just below it. Every triangle is handled on its own with this rule, so
 *   neighbouring triangles always agree and the loops always close on a closed mesh.
 *
 *   Plane coordinates (u, v) of a point, per axis, chosen so that pictures have the
 *   natural orientation (v up):
 *     axis 0 (x = value): (u, v) = (y, z)
 *     axis 1 (y = value): (u, v) = (x, z)
 *     axis 2 (z = value): (u, v) = (x, y)
 *   Orientation: in the (u, v) plane (u to the right, v up) an outer boundary is
 *   counter-clockwise (material on its left, positive shoelace area) and a hole is
 *   clockwise. The signed areas of all loops add up to the area of the cut material.
 */
#ifndef SVAM_RENDER_H
#define SVAM_RENDER_H

#include "svam/common.h"
#include "svam/io.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Closed polygons in plane coordinates.
 *   P: #np×2 doubles (u, v), the points of every loop, loop after loop; a loop's last
 *      point is joined to its first (it is not repeated).
 *   start: #(nloops+1) size_t; loop k is points start[k] .. start[k+1]-1 (≥ 3 points);
 *      start[nloops] == np. NULL when nloops == 0.
 * Both arrays are allocated with ctx's allocator by svam_render_section and owned by
 * the caller: release with svam_polygons_free. */
typedef struct svam_polygons {
    double *P;
    size_t *start;
    size_t np;
    size_t nloops;
} svam_polygons;

/* Free the arrays through ctx's allocator and zero the struct. NULL-safe. */
void svam_polygons_free(svam_ctx *ctx, svam_polygons *p);

/* Signed shoelace area of loop k (k < nloops): positive when counter-clockwise. */
double svam_polygon_area(const svam_polygons *p, size_t k);
/* Sum of the signed areas of all loops (the area of material inside, holes subtracted). */
double svam_polygons_area(const svam_polygons *p);

/* The section of m by the plane {x_axis = value} (see the top of this file).
 * Preconditions: m closed and consistently oriented with outward normals, vertices
 * shared (welded). axis 0, 1 or 2; value finite.
 * Loops are produced in a deterministic order (by the smallest key of their first
 * point); a section that touches itself at a mesh vertex exactly on the plane may be
 * returned as one loop passing twice through that vertex.
 * Errors: SVAM_E_INVALID_ARG (axis, value, an index ≥ nv, a non-finite coordinate),
 * SVAM_E_BAD_MESH (the cut does not close: the mesh is open or not consistently
 * oriented, the message names the mesh edge), SVAM_E_NOMEM. *out zeroed on failure. */
svam_status svam_render_section(svam_ctx *ctx, const svam_mesh *m, int axis, double value,
                                svam_polygons *out);

/* ---- pictures ---------------------------------------------------------------------- */

/* Default colours (0xRRGGBB). */
#define SVAM_RENDER_RGB_MATERIAL_1 0x1F5BD8u  /* blue */
#define SVAM_RENDER_RGB_MATERIAL_2 0xF28C28u  /* orange */
#define SVAM_RENDER_RGB_COMPONENT 0x9A9A9Au   /* grey */
#define SVAM_RENDER_RGB_OUTLINE 0x202020u     /* dark line */
#define SVAM_RENDER_RGB_BACKGROUND 0xFFFFFFu

/* One mesh of a picture. Layers are painted in array order (later ones on top). */
typedef struct svam_render_layer {
    const svam_mesh *mesh;  /* borrowed; closed, outward, welded (as svam_render_section) */
    uint32_t rgb;           /* fill colour, or the line colour of an outline layer */
    int outline;            /* 0 = filled section; 1 = the section's loops drawn as a line
                               of style->line_width pixels, not filled */
    const char *name;       /* SVG id of the layer's path; letters, digits, '_', '-' only;
                               NULL = "layer_<i+1>" */
    /* Optional, filled layers: colour the section's loops by group. loop_group has one
     * entry per loop of the section (svam_render_section of this mesh by the same plane,
     * in its order): a group 0..ngroups-1, or -1 for the layer's rgb. Each group's loops
     * are filled together (an outer loop and its holes must share a group), the -1 loops
     * first, then group 0, 1, ... in group_rgb[g]; in SVG each non-empty group is a path
     * of id "<name>_<g>". NULL (default): one colour. */
    const int32_t *loop_group;
    const uint32_t *group_rgb;
    size_t ngroups;
} svam_render_layer;

enum { SVAM_RENDER_NONZERO = 0, SVAM_RENDER_EVEN_ODD = 1 };

typedef struct svam_render_style {
    size_t struct_size;   /* = sizeof(svam_render_style); set by svam_render_style_init */
    uint32_t width;       /* picture width in pixels (SVG: its user units); default 1200 */
    uint32_t height;      /* 0 (default) = from the view's aspect ratio */
    uint32_t background;  /* default SVAM_RENDER_RGB_BACKGROUND */
    double margin;        /* pixels around the view; default 10 */
    double line_width;    /* outline layers, pixels; default 2 */
    int fill_rule;        /* SVAM_RENDER_NONZERO (default) or SVAM_RENDER_EVEN_ODD */
    int has_view;         /* 0 (default): the view is the bounding box, in plane
                             coordinates, of all layers' meshes (the same framing for
                             every plane of one axis); 1: view[] below */
    double view[4];       /* umin, vmin, umax, vmax (has_view = 1) */
} svam_render_style;

void svam_render_style_init(svam_render_style *s);

/* Pixel mapping: scale s = min((W − 2·margin)/(umax − umin), (H − 2·margin)/(vmax − vmin)),
 * the view centred; pixel (i, j) (j = 0 the top row) covers the square whose centre is
 * at x = i + 0.5, y = j + 0.5 in picture units, where x grows with u and y decreases with
 * v. A PNG pixel takes a filled layer's colour when its centre is inside that layer's
 * polygons (style->fill_rule), so a layer's pixel count ≈ its section area · s².
 * Zero-extent views (a flat mesh) are widened to 1 unit. */

/* The layer index of every loop of a SVAM's section by one plane: m1 and m2 the
 * sections of material_1 and material_2, comp[0..ncomp) those of the components, by the
 * same plane (ncomp may be 0). Each material's loops are grouped into regions (an outer,
 * counter-clockwise loop with the clockwise holes it immediately contains). Layer 0: a
 * material-1 region with a hole that shares no point with material 2 (a component's
 * hole), or whose boundary passes within eps of the first point of a component loop.
 * Two regions of different materials are neighbours when their loops share a point
 * exactly (the output meshes share their interface triangles, and a section point is
 * computed from its edge's two end points alone, so both sections hold it bitwise), and
 * neighbouring bands differ by one, up from layer 0: into the region around (whose hole
 * holds this one) one more, into a region in a hole of this one one less (the bands
 * around a component the plane passes above or below, met from outside), and, last,
 * between regions side by side (bands cut by the outline) one more unless that passes
 * max_index (the number of layers - 1; -1 = not known), else one less.
 * idx1 (#m1->nloops) and idx2 (#m2->nloops) receive it per loop, -1 for the loops of a
 * region the graph does not reach (cut off by the outline in this plane).
 * Errors: SVAM_E_NOMEM. */
svam_status svam_render_layer_index(svam_ctx *ctx, const svam_polygons *m1,
                                    const svam_polygons *m2, const svam_polygons *comp,
                                    size_t ncomp, double eps, int max_index, int32_t *idx1,
                                    int32_t *idx2);

/* Write the section of layers[0..n-1] by the plane {x_axis = value} as an SVG file:
 * a background rectangle, then one <path> per layer whose section is not empty (fill =
 * its colour and fill-rule, or stroke only for outline layers), coordinates in picture
 * units with 3 decimals ('.' whatever the locale). style may be NULL (defaults).
 * Deterministic bytes. Atomic (see svam/io.h). Errors as svam_render_section (the
 * message is prefixed by the layer's name), SVAM_E_INVALID_ARG (n == 0, a bad style),
 * SVAM_E_IO, SVAM_E_NOMEM. */
svam_status svam_render_section_svg(svam_ctx *ctx, const char *path,
                                    const svam_render_layer *layers, size_t n, int axis,
                                    double value, const svam_render_style *style);
svam_status svam_render_section_svg_to(svam_ctx *ctx, svam_io_writer *w,
                                       const svam_render_layer *layers, size_t n, int axis,
                                       double value, const svam_render_style *style);

/* The same as a PNG (8-bit RGB, through svam_io_write_png), rasterised in-house by
 * scanlines through pixel centres from the exact polygons; no anti-aliasing. */
svam_status svam_render_section_png(svam_ctx *ctx, const char *path,
                                    const svam_render_layer *layers, size_t n, int axis,
                                    double value, const svam_render_style *style);
svam_status svam_render_section_png_to(svam_ctx *ctx, svam_io_writer *w,
                                       const svam_render_layer *layers, size_t n, int axis,
                                       double value, const svam_render_style *style);

/* The picture in memory: *rgb = #height×#width×3 bytes (top row first), allocated with
 * ctx's allocator, owned by the caller (release with svam_render_rgb_free); *width and
 * *height receive the size. Outputs zeroed (NULL, 0, 0) on failure. */
svam_status svam_render_section_rgb(svam_ctx *ctx, const svam_render_layer *layers, size_t n,
                                    int axis, double value, const svam_render_style *style,
                                    uint8_t **rgb, uint32_t *width, uint32_t *height);
/* Release a picture from svam_render_section_rgb. NULL-safe. */
void svam_render_rgb_free(svam_ctx *ctx, uint8_t *rgb);

#ifdef __cplusplus
}
#endif
#endif
