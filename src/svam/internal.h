/* svam/internal.h — helpers shared by the pipeline's files. */
#ifndef SVAM_PIPELINE_INTERNAL_H
#define SVAM_PIPELINE_INTERNAL_H
#include "svam/svam.h"
#include "svam/voronoi.h"
#include "core/internal.h"

/* Fill eps_o, eps_e, stretch, eps_transform, f_c, thickness_spread from the options and
 * the thicknesses already in rep. */
void svam__report_physics(svam_report *rep, const svam_options *opt);
void svam__report_warn(svam_report *rep, const char *fmt, ...) SVAM__PRINTF(2, 3);

/* ---- the PLC's facets (plc_names.c) ------------------------------------------------ */

#define SVAM__COMPONENT_MARKER_BASE 10 /* facet marker of component c's surface: base + c */
#define SVAM__INTERFACE_MARKER 1       /* a facet between two cells */
#define SVAM__BOX_MARKER 2             /* a piece of the bounding box */

/* "component N (name)", or "component N" without a name (i: 0-based index into in). */
void svam__component_label(const svam_input *in, size_t i, char *buf, size_t size);

/* What PLC facet f is, for TetGen's failure messages (svam_tet_options.describe_facet;
 * user: a svam__facet_names). The PLC holds the cells' triangles first, in their order,
 * then each component's triangles (marker base + component). */
typedef struct svam__facet_names {
    const svam_input *comps;
    const svam_cells *cells;
    const int32_t *marker;
} svam__facet_names;
void svam__describe_plc_facet(void *user, size_t f, char *buf, size_t size);

/* ---- mesh adaptation (adapt.c) ----------------------------------------------------- */

/* Signed volume of tet t of tm (positive for a positively oriented tet). */
double svam__tet_volume(const svam_tetmesh *tm, size_t t);

/* Below this fraction of the median |∇u| the interface estimate stops dividing by the
 * gradient (see gradient_floor in adapt.c). */
#define SVAM__ADAPT_GRADIENT_FLOOR 0.05
/* Edges are split down to this fraction of what the O(h²) estimate says would just reach
 * the tolerance, so that one more pass is rarely needed. */
#define SVAM__ADAPT_MARGIN 0.8
/* Refinement stops when a pass leaves more than this fraction of the previous pass's
 * volume beyond the tolerance: what remains does not shrink under bisection (tets on
 * cell walls whose edges lie on the walls), and another pass would only add tets. */
#define SVAM__ADAPT_STALL 0.8
/* Tets of the next meshing per tet of this one, beyond the growth in vertices: TetGen's
 * quality refinement grades the mesh around the new vertices (measured on the demo at
 * tolerance 0.3: 1.46 for the first refinement, 1.05 to 1.17 for the later ones, so this
 * over-predicts). Refinement stops before a meshing predicted past half of max_tets. */
#define SVAM__ADAPT_GROWTH 1.5
/* No level is placed within this fraction of one band (1/N) of a cell wall's u = 1. */
#define SVAM__ADAPT_WALL_BAND 0.25

typedef struct svam__adapt_step {
    svam__vec points;    /* doubles, #n×3: midpoints of the edges to split (owned) */
    double max_error;    /* largest estimated interface displacement over counted tets */
    size_t counted;      /* tets that count (inside the outline's reach) */
    size_t over;         /* of those, how many exceed the tolerance */
    double counted_volume, over_volume; /* their volumes */
} svam__adapt_step;

/* Estimate, per tet, how far the interfaces of the field u (#nv; fixed #nv marks the
 * boundary values) lie from the converged field's (svam_fem_interpolation_error /
 * |∇u|, cells never averaged together: cell #nt), over the tets that count (reach #nt
 * nonzero: inside the outline's reach; not all four vertices fixed; not wholly at
 * u >= wall_level), and the midpoints of the edges of the tets beyond tol that are
 * longer than the O(h²) estimate allows (none on a facet, none shorter than tol). */
svam_status svam__adapt_refine(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                               const uint8_t *fixed, const int32_t *cell, const uint8_t *reach,
                               double tol, double wall_level, svam__adapt_step *out);

/* ---- the TetGen input (plc.c) ------------------------------------------------------- */

/* The PLC TetGen meshes: the cell walls and box pieces (each vertex used once), then
 * every component's surface, marked per component, with a point inside each as a hole. */
typedef struct svam__plc {
    svam__vec V;       /* doubles, #nv×3 */
    svam__vec T;       /* uint32, #nt×3 */
    svam__vec marker;  /* int32, #nt: SVAM__*_MARKER */
    svam__vec holes;   /* doubles, #n×3 */
    size_t comp_vertex_first; /* component vertices start here in V */
    size_t *comp_vfirst;      /* #n+1: component c's vertices are [comp_vfirst[c], [c+1]) */
} svam__plc;

svam_status svam__plc_build(svam_ctx *ctx, const svam_input *comps, size_t n,
                            const svam_cells *cells, svam__plc *p);
void svam__plc_free(svam_ctx *ctx, svam__plc *p);
/* *fixed, *u (#tm->nv, owned by the caller): u = 1 on the vertices of cell-wall and box
 * faces, then u = 0 on component faces (a vertex on both would be a component touching
 * a wall, which the cells stage refuses). */
svam_status svam__plc_dirichlet(svam_ctx *ctx, const svam_tetmesh *tm, uint8_t **fixed,
                                double **u);
/* *out (#tm->nt, owned by the caller): the component whose cell holds each tet (TetGen's
 * region → the component whose surface vertices the region's tets touch), -1 for none. */
svam_status svam__plc_tet_cells(svam_ctx *ctx, const svam_tetmesh *tm, const svam__plc *p,
                                size_t n, int32_t **out);

/* layer_levels.c: what stage 5 hands the layers. */
typedef struct svam__levels {
    uint8_t *whole;         /* #nt: 1 where the tet's four vertices are inside the outline */
    double *inside_volume;  /* #nt: volume of each tet inside the outline */
    const double *field;    /* #nv: the field whose levels are the interfaces: u itself,
                               or own_field (equal layers) */
    double *own_field;
    double *levels;         /* #nlevels interface levels (NULL: from N and f) */
    size_t nlevels;
    size_t cells_equalized;
    int layers;             /* N used (chosen from the design frequency when o->layers = 0) */
} svam__levels;

/* The tets inside the outline (domain: #nt, the tets the layers are built in, or NULL),
 * the field (equalised per cell, tet_cell #nt, unless o->level_rule is
 * SVAM_LEVELS_FIELD) and the levels (fill by volume unless o->fill_by_volume is 0), for
 * o->layers layers, or, when o->layers is 0, for the fewest layers whose thickest (p95)
 * holds the quarter wave of o->design_frequency: SVAM_E_GEOMETRY with the numbers when
 * that needs more than 1000 layers or makes the thinnest (p1) thinner than o->min_wall.
 * The levels are always given (lv->levels). */
svam_status svam__layer_levels(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                               const int32_t *tet_cell, const svam_mesh *outline,
                               const uint8_t *domain, const svam_options *o, svam__levels *lv);
void svam__levels_free(svam_ctx *ctx, svam__levels *lv);

/* report_layers.c: measure the layers (field u, interface levels, #nt volumes of the
 * tets inside the outline), fill rep's thickness figures and physics, and warn about
 * layers below the printable wall or too thick for the design frequency. */
svam_status svam__report_layers(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                                const double *levels, size_t nlevels,
                                const double *inside_volume, const uint8_t *whole,
                                const svam_mesh *outline,
                                const svam_options *o, svam_report *rep);
/* c0 / (4 f sqrt(eps_max)) in mm: the thickest layer the quarter-wave rule allows at f. */
double svam__quarter_wave_mm(double frequency_hz, const svam_options *o);
/* Diagonal of the outline's bounding box (of the tet mesh's when outline is NULL). */
double svam__outline_diagonal(const svam_tetmesh *tm, const svam_mesh *outline);
#endif
