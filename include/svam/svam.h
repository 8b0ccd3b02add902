/* svam/svam.h — the manual.
 *
 * svam fills the space between the components of a 3D-printed volumetric circuit with a
 * spatially-variant anisotropic metamaterial (SVAM): thin alternating layers of two
 * dielectrics that wrap every component, meet smoothly between components and are
 * clipped to the circuit's outline. It returns one closed, printable mesh per material
 * and a report of what the layers do electromagnetically.
 *
 * The method, one stage per module (each usable on its own through its header):
 *   io       read/validate STL and OBJ, write STL/OBJ/VTK atomically      (svam/io.h)
 *   geom     exact predicates, mesh diagnosis and repair                   (svam/predicates.h, svam/mesh.h)
 *   voronoi  exact 3D Delaunay of surface samples, one Voronoi cell per
 *            component, clipped to a bounding box                          (svam/voronoi.h)
 *   tet      TetGen 1.5 behind a C shim, run isolated in a child process   (svam/tet.h)
 *   fem      P1 Laplace, CSR, preconditioned CG                           (svam/fem.h)
 *   layers   interval volumes of the field: two closed material solids     (svam/layers.h)
 *   csg      exact Booleans (clip the solids to the outline)               (svam/csg.h)
 *   render   exact plane sections, SVG/PNG pictures of them                (svam/render.h)
 *   em       2D full-wave FDFD, the slab coupler and its exact supermodes  (svam/em.h)
 *   svam     this header: the pipeline that ties them together
 *
 * Units: svam does not care, but the report's physics (wavelengths, printable wall)
 * assumes millimetres.
 *
 * Minimal use:
 *
 *     svam_ctx ctx;             svam_ctx_init(&ctx);
 *     svam_options opt;         svam_options_init(&opt);  opt.layers = 8;
 *     svam_input in[2] = {{&relay, "relay.stl"}, {&chip, "chip.stl"}};
 *     svam_result res;
 *     if (svam_generate(&ctx, in, 2, &outline, &opt, &res) != SVAM_OK)
 *         fprintf(stderr, "%s\n", ctx.message);
 *     ... res.material[0], res.material[1], res.report ...
 *     svam_result_free(&ctx, &res);
 *
 * Threading: svam_generate is reentrant; run several at once with separate contexts.
 * Determinism: the same inputs and options give byte-identical outputs.
 * TetGen (AGPL-3.0) is linked behind src/tet only; see README.
 */
#ifndef SVAM_SVAM_H
#define SVAM_SVAM_H

#include "svam/common.h"
#include "svam/predicates.h"
#include "svam/mesh.h"
#include "svam/io.h"
#include "svam/voronoi.h"
#include "svam/tet.h"
#include "svam/fem.h"
#include "svam/layers.h"
#include "svam/csg.h"
#include "svam/render.h"
#include "svam/em.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Options ---------------------------------------------------------------------- */

/* The wall time svam_generate allows its TetGen child even without max_seconds, s. */
#define SVAM_GENERATE_TETGEN_MAX_SECONDS 900.0

typedef struct svam_options {
    size_t struct_size;      /* = sizeof(svam_options); set by svam_options_init */
    int layers;              /* N, number of layers (bands of u), 1..1000; default 8.
                                0 with a design_frequency: the fewest layers whose
                                thickest (p95) holds the quarter wave c0/(4 f √ε_max)
                                inside the outline, with the thinnest (p1) no thinner
                                than min_wall (else SVAM_E_GEOMETRY with the numbers) */
    double fill;             /* fill factor f of material 1 in each period, (0,1); 0.5 */
    double eps1, eps2;       /* relative permittivities of material 1 and 2; 10 and 2.5 */
    double box_scale;        /* bounding box side / largest component distance; 5 */
    double spacing;          /* surface sampling spacing h for the Voronoi sites; 0 = auto */
    double mesh_size;        /* H, mm: no tet larger than a regular tet of edge 4 H (the
                                far box; near the components the tets follow the
                                components' and cell walls' triangles); 0 = auto: edge
                                = box side / 12 */
    double quality;          /* TetGen radius-edge bound (>= 1.2), 0 = none; 1.6 */
    double solver_tol;       /* relative residual of the Laplace solve; 1e-8 */
    double min_wall;         /* thinnest printable layer (warning below it), mm; 0.4 */
    double design_frequency; /* Hz; 0 = none. Reported against f_c; sets N when
                                layers = 0 */
    size_t max_tets;         /* stop with SVAM_E_LIMIT beyond this many tets; 0 =
                                SVAM_TET_DEFAULT_MAX_TETS (20M) */
    int check_outputs;       /* verify the material solids exactly (slower); 1 */
    int fill_by_volume;      /* 1 (default): place the level between the two materials of
                                each period so that material 1 holds the fraction `fill`
                                of the period's volume inside the outline; 0: the field
                                rule u = (2p + 2f)/N (thinner material 1 where the layers
                                thicken away from a component) */
    int float_output;        /* 1 (default): material coordinates are float32-exact, so a
                                binary STL keeps the checked mesh bit for bit (rounding
                                that would fold a sliver collapses its tiny edge instead:
                                svam_mesh_round_float32; if even that fails, the doubles
                                stay and the report warns); 0: exact doubles */
    double max_seconds;      /* wall-clock budget of the whole call, s; 0 (default) = no
                                budget for the call. Checked at every progress point (and
                                given to TetGen's child as its time cap): past it,
                                SVAM_E_LIMIT "time limit (max_seconds) of S s reached
                                during STAGE, after T s". Whatever it is, TetGen alone
                                never runs longer than SVAM_GENERATE_TETGEN_MAX_SECONDS
                                (a runaway refinement ends as SVAM_E_LIMIT, not a hang) */
    size_t max_memory_mb;    /* peak-memory budget, MiB; 0 (default) = none. Before each
                                heavy stage svam estimates its memory from the sizes known
                                then (sites before the cells, box volume / largest tet
                                volume before TetGen, the tets after it, the material
                                triangles before clipping) and refuses with SVAM_E_LIMIT
                                "memory limit (max_memory_mb) of M MiB: ... would need about
                                X MiB for ..." when the estimate exceeds it; TetGen's child
                                may grow its address space by at most this much. The
                                estimate counts svam's heap, not the host's. */
    double tolerance;        /* mm: how far, at most, an interface inside the outline may
                                lie from the same level set of the converged field
                                (estimated per tet from a recovered Hessian of u divided
                                by |∇u|, conservative by about 3 on smooth fields). The
                                tet mesh is refined where the layers are kept until the
                                estimate is below it (at most SVAM_MAX_MESH_PASSES
                                meshings, fewer when a pass no longer reduces what is
                                above the tolerance: the report gives the estimate
                                reached and where it is still above, with a warning).
                                0 = one mesh, no estimate. Default 0.1 */
    unsigned repair;         /* 0 (default): components must be valid solids. Otherwise
                                SVAM_REPAIR_* flags (svam/mesh.h): each component that is
                                not a valid solid is repaired first (svam_mesh_repair; then
                                svam_csg_self_union with SVAM_REPAIR_UNION), one report
                                warning per repaired component says what was done; one that
                                stays invalid is refused with SVAM_E_BAD_MESH naming it */
    double repair_weld_tolerance; /* weld tolerance of the repairs; 0 (default) = auto */
    size_t repair_max_hole_edges; /* largest hole the repairs fill; 0 (default) = 100 */
    int level_rule;          /* SVAM_LEVELS_EQUAL (default): in each cell the interfaces
                                are the level sets of u placed so that the layers have
                                equal mean thickness inside the outline
                                (svam_layers_equalize); SVAM_LEVELS_FIELD: the levels
                                u = k/N (thin near small components, thick far out) */
} svam_options;

#define SVAM_LEVELS_EQUAL 0
#define SVAM_LEVELS_FIELD 1

/* How many times svam_generate meshes the cells at most to reach options.tolerance. */
#define SVAM_MAX_MESH_PASSES 5

void svam_options_init(svam_options *opt);

/* One component: a closed, outward, 2-manifold mesh, and a name for messages
 * ("relay.stl"; may be NULL). The mesh is only read. */
typedef struct svam_input {
    const svam_mesh *mesh;
    const char *name;
} svam_input;

/* ---- Report ----------------------------------------------------------------------- */

#define SVAM_MAX_WARNINGS 16

typedef struct svam_report {
    size_t struct_size;
    /* sizes */
    size_t components;
    size_t sites, delaunay_tets, cell_triangles;
    size_t tet_vertices, tets, unknowns;
    int cg_iterations;
    double cg_residual;
    size_t output_triangles[2];
    size_t output_shells[2];
    /* stage times (seconds) */
    double t_validate, t_cells, t_tetgen, t_fem, t_layers, t_clip, t_check, t_total;
    /* geometry */
    double box[6];             /* xmin ymin zmin xmax ymax zmax of the bounding box */
    double spacing_used;       /* surface sampling h actually used */
    double volume[2];          /* of each material solid after clipping */
    double volume_components;  /* of the components inside the outline */
    double volume_outline;     /* of the outline as given */
    double volume_error;       /* |V1 + V2 + Vc - Vg| / Vg, Vg = volume_outline_on_grid */
    double fill_measured;      /* V1 / (V1 + V2) */
    /* physics (docs/design.md §2) */
    double eps_o, eps_e;       /* ordinary (along layers) and extraordinary permittivity */
    double stretch;            /* a = sqrt(eps_o / eps_e) */
    double eps_transform;      /* sqrt(eps_o * eps_e) */
    double t_max, t_min, t_mean;  /* layer thickness inside the outline, mm, from
                                     layer_thickness below: the thickest sample of either
                                     material, the smaller p1 (what the min-wall check
                                     uses) and the volume-weighted mean of both */
    double thickness_spread;   /* t_p95 / the smaller p5 */
    double f_c;                /* c0 / (4 t_p95 sqrt(eps_max)), Hz: the frequency up to
                                  which 95% of the volume holds the quarter-wave rule */
    /* mesh adaptation to options.tolerance */
    int mesh_passes;             /* TetGen runs made (1 without a tolerance) */
    double interface_error;      /* estimated largest interface displacement inside the
                                    outline's reach on the final mesh, mm (0 if none) */
    double interface_over_fraction; /* fraction of that volume where the estimate is
                                    still above options.tolerance */
    size_t tets_inside, tets_outside; /* final tets within / beyond the outline's reach */
    /* warnings and repairs, each one line */
    int nwarnings;
    char warnings[SVAM_MAX_WARNINGS][160];
    /* Layer thickness inside the outline as a distribution by volume, per material
     * (index 0 = material 1): the shortest chord between the two interfaces bounding a
     * layer, around ∇u, from points of up to about 16384 tets drawn by volume, weighted
     * by the volume inside the outline (svam_layers_measure_thickness). */
    svam_layers_thickness layer_thickness[2];
    double t_p95;              /* the larger p95 of the two materials, mm */
    size_t thickness_dropped;  /* flat tets and unresolved lines, not counted */
    int layers_used;           /* N (chosen from design_frequency when options.layers = 0) */
    /* the clip's snapping: the materials' faces on the outline lie on the outline with its
       vertices moved to the nearest multiple of grid_step (svam_csg_snapped_volume) */
    double grid_step;              /* model units; 0 when nothing was clipped */
    double volume_outline_on_grid; /* the volume of that snapped outline */
} svam_report;

/* ---- Generation ------------------------------------------------------------------- */

typedef struct svam_result {
    svam_mesh material[2];  /* material_1, material_2: closed, outward, 2-manifold; their
                               shared faces coincide with opposite orientation. Owned. */
    svam_report report;
    svam_tetmesh tets;      /* the tet mesh of box minus components (for --vtk). Owned. */
    double *u;              /* #tets.nv Laplace field. Owned. */
    int32_t *tet_cell;      /* #tets.nt the component whose cell holds the tet. Owned. */
} svam_result;

/* Run the whole method. components: #n inputs (n >= 1); outline: the shapefile, a closed
 * outward mesh that the result is clipped to (NULL = no clipping: the bounding box).
 * Progress goes to ctx->progress. The stages, in order, with the nested stages of the
 * modules each one calls (a stage name may repeat, its fraction restarting at 0):
 *   "validate"  the inputs (and "diagnose", "self-intersections" for each mesh)
 *   "cells"     the Voronoi cells ("delaunay" of the samples, "clean" of the walls)
 *   "tetgen"    the tet mesh
 *   "fem"       the Laplace solve
 *   "layers"    the material solids in the tets
 *   "clip"      the clip to the outline ("csg" for each Boolean)
 *   "float rounding"  svam_mesh_round_float32 (or the touching-sheet separation)
 *   "check"     the exact final check ("diagnose", "self-intersections")
 * A nonzero return cancels (SVAM_E_CANCELLED). With max_seconds set, the deadline is
 * checked at the same points (through svam_generate's own copy of the context: ctx's
 * callback and fields are never changed). On failure *out is zeroed and ctx->message
 * names the component / defect; on success ctx->message is left as it was. */
svam_status svam_generate(svam_ctx *ctx, const svam_input *components, size_t n,
                          const svam_mesh *outline, const svam_options *opt,
                          svam_result *out);

void svam_result_free(svam_ctx *ctx, svam_result *res);

/* The report as a JSON object (UTF-8, NUL-terminated, deterministic key order) allocated
 * with ctx's allocator; free with the same allocator (svam_free). opt = the options used
 * (echoed); names = #n component names (may be NULL). */
svam_status svam_report_json(svam_ctx *ctx, const svam_report *rep, const svam_options *opt,
                             const svam_input *components, size_t n, char **json);

/* Free memory svam returned as a plain block (e.g. svam_report_json's string). */
void svam_free(svam_ctx *ctx, void *ptr);

/* ---- For language bindings (ctypes, cffi) that cannot mirror the structs --------- */

/* sizeof(svam_ctx), sizeof(svam_options), sizeof(svam_result) of this library. */
size_t svam_sizeof_ctx(void);
size_t svam_sizeof_options(void);
size_t svam_sizeof_result(void);
/* Set one option by its field name ("layers", "fill", "eps1", "eps2", "box_scale",
 * "spacing", "mesh_size", "quality", "solver_tol", "min_wall", "design_frequency",
 * "max_tets", "check_outputs", "fill_by_volume", "float_output", "max_seconds",
 * "max_memory_mb", "tolerance", "level_rule": SVAM_LEVELS_EQUAL or SVAM_LEVELS_FIELD).
 * SVAM_E_INVALID_ARG for an unknown name, and for a value the field cannot hold: "layers"
 * outside ±1e9, "max_tets" or "max_memory_mb" negative or above 1e15, NaN or infinite
 * for any of the three (the option is then unchanged). Integer fields take the value
 * truncated toward zero. Every other value is stored as given and checked by
 * svam_generate. */
svam_status svam_options_set(svam_options *opt, const char *name, double value);
/* Material k (0 or 1) of a result; NULL for another k. */
const svam_mesh *svam_result_material(const svam_result *res, int k);
/* The report of a result. */
const svam_report *svam_result_report(const svam_result *res);

/* ---- The demo circuit and simple shapes ------------------------------------------- */

/* A circuit like the one of the paper svam implements: six components (SMD-like boxes,
 * through-hole-like cylinders, one box rotated at an odd angle) inside a box outline.
 * components: #n meshes allocated as one array (free each mesh, then svam_free the array);
 * names: static strings. */
svam_status svam_demo_circuit(svam_ctx *ctx, svam_mesh **components, const char *const **names,
                              size_t *n, svam_mesh *outline);

/* Placement: rotate about z, then y, then x (degrees), then translate. */
typedef struct svam_placement {
    double rotate_deg[3];
    double translate[3];
} svam_placement;

/* Closed, outward meshes centred at the origin before placement (p may be NULL). */
svam_status svam_shape_box(svam_ctx *ctx, const double size[3], const svam_placement *p,
                           svam_mesh *out);
svam_status svam_shape_cylinder(svam_ctx *ctx, double radius, double height, int segments,
                                const svam_placement *p, svam_mesh *out);
svam_status svam_shape_sphere(svam_ctx *ctx, double radius, int rings, int segments,
                              const svam_placement *p, svam_mesh *out);

#ifdef __cplusplus
}
#endif
#endif
