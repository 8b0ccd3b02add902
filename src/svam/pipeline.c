/* svam/pipeline.c — svam_generate: components and outline in, two material solids and a
 * report out, one module per stage (docs/design.md §2; the stage names are the
 * progress stages listed at svam_generate in svam.h).
 * Based on: the SVAM method for 3D volumetric circuits (Voronoi cells per component,
 * Laplace field per cell, layers at its isosurfaces, clipped to the outline). */
#define _XOPEN_SOURCE 700
#include "svam/internal.h"
#include "geom/internal.h"
#include "svam/limits.h"
#include "svam/repair_inputs.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>


/* 6√2: a regular tet of edge a has volume a³ / (6√2). */
#define REGULAR_TET_VOLUME_DIVISOR 8.48528137423857
/* Without mesh_size the largest tet is a regular one of edge box side / 12. */
#define AUTO_BOX_EDGE_DIVISOR 12.0
/* mesh_size H bounds the largest tet to a regular one of edge 4 H: near the components
 * the tets are as fine as the components' and walls' own triangles, so the bound acts
 * in the far box, which only carries the boundary value u = 1. */
#define MESH_SIZE_TO_LARGEST_EDGE 4.0
/* CG iterations of the Laplace solve: AMG converges in tens; 5000 only ends a solve
 * that stalls, as SVAM_E_NOT_CONVERGED. */
#define LAPLACE_MAX_ITERATIONS 5000
/* Fewer Laplace unknowns than this per component: the field is a tet or two across each
 * layer (e.g. when TetGen's retries ended on the plain CDT, which adds no vertex off
 * the facets), and the layers show the mesh rather than the field: a warning. */
#define FEW_UNKNOWNS_PER_COMPONENT 100

void svam_options_init(svam_options *o)
{
    memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    o->layers = 8;
    o->fill = 0.5;
    o->eps1 = 10.0;
    o->eps2 = 2.5;
    o->box_scale = 5.0;
    o->quality = 1.6;
    o->solver_tol = 1e-8;
    o->min_wall = 0.4;
    o->check_outputs = 1;
    o->fill_by_volume = 1;
    o->float_output = 1;
    o->tolerance = 0.1;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int is_finite_positive(double x) { return isfinite(x) && x > 0; }

static svam_status check_options(svam_ctx *ctx, const svam_options *o)
{
    if (svam__options_check(ctx, o, sizeof *o, "svam_options"))
        return SVAM_E_INVALID_ARG;
    if (o->layers < (o->design_frequency > 0 ? 0 : 1) || o->layers > 1000)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers must be 1..1000, or 0 with a "
                          "design frequency (got %d)", o->layers);
    if (!(isfinite(o->fill) && o->fill > 0 && o->fill < 1))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "fill factor must be strictly between 0 and 1 (got %g)", o->fill);
    if (!is_finite_positive(o->eps1) || !is_finite_positive(o->eps2))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "permittivities must be positive and finite (eps1 %g, eps2 %g)",
                          o->eps1, o->eps2);
    if (!(isfinite(o->box_scale) && o->box_scale >= 1.5 && o->box_scale <= 1000))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "box scale must be 1.5..1000 (got %g)",
                          o->box_scale);
    if (!(isfinite(o->spacing) && o->spacing >= 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "spacing must be >= 0 (0 = automatic; got %g)", o->spacing);
    if (!(isfinite(o->mesh_size) && o->mesh_size >= 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "mesh size must be >= 0 (0 = automatic; got %g)", o->mesh_size);
    if (!(isfinite(o->quality) && (o->quality == 0 || o->quality >= 1.2)))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "quality (radius-edge ratio) must be 0 or >= 1.2 (got %g)",
                          o->quality);
    if (!(isfinite(o->solver_tol) && o->solver_tol > 0 && o->solver_tol < 1))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "solver tolerance must be in (0, 1) (got %g)", o->solver_tol);
    if (!(isfinite(o->min_wall) && o->min_wall >= 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "minimum wall must be >= 0 (got %g)",
                          o->min_wall);
    if (!(isfinite(o->tolerance) && o->tolerance >= 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "tolerance must be >= 0 mm (0 = no mesh adaptation; got %g)",
                          o->tolerance);
    if (o->level_rule != SVAM_LEVELS_EQUAL && o->level_rule != SVAM_LEVELS_FIELD)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "level rule must be SVAM_LEVELS_EQUAL or "
                          "SVAM_LEVELS_FIELD (got %d)", o->level_rule);
    if (!(isfinite(o->design_frequency) && o->design_frequency >= 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "design frequency must be >= 0 Hz (got %g)", o->design_frequency);
    return svam__limits_check_options(ctx, o);
}

/* ---- stage "validate": the inputs --------------------------------------------------- */

static svam_status validate_inputs(svam_ctx *ctx, const svam_input *comps, size_t n,
                                   const svam_mesh *outline)
{
    char what[160];
    size_t i;
    svam_status st;
    double obox[6], cbox[6];
    if (n < 1 || !comps)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "no components given");
    for (i = 0; i < n; i++) {
        svam__component_label(comps, i, what, sizeof what);
        if (!comps[i].mesh)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "%s: no mesh", what);
        st = svam_mesh_require_solid(ctx, comps[i].mesh, what);
        if (st)
            return st;
        st = svam__progress(ctx, "validate", (double)(i + 1) / (double)(n + 1));
        if (st)
            return st;
    }
    if (!outline)
        return SVAM_OK;
    st = svam_mesh_require_solid(ctx, outline, "outline");
    if (st)
        return st;
    svam_mesh_bbox(outline, obox);
    for (i = 0; i < n; i++) {
        svam_mesh_bbox(comps[i].mesh, cbox);
        if (cbox[3] <= obox[0] || cbox[0] >= obox[3] || cbox[4] <= obox[1] ||
            cbox[1] >= obox[4] || cbox[5] <= obox[2] || cbox[2] >= obox[5]) {
            svam__component_label(comps, i, what, sizeof what);
            return svam__fail(ctx, SVAM_E_GEOMETRY,
                              "%s lies outside the outline (its bounding box does not meet "
                              "the outline's)",
                              what);
        }
    }
    return SVAM_OK;
}

/* ---- stage "layers": which tets the layers are built in ----------------------------- */

/* Only the tets whose bounding boxes meet the outline's (grown by 1% of its diagonal)
 * can end up inside it: building the solids there alone keeps the Boolean with the
 * outline small and its snapping grid fine. */
static svam_status tets_near_outline(svam_ctx *ctx, const svam_tetmesh *tm,
                                     const svam_mesh *outline, uint8_t **out)
{
    double b[6], grow;
    size_t t;
    int k;
    uint8_t *mask = (uint8_t *)svam__malloc(ctx, tm->nt);
    if (!mask)
        return svam__nomem(ctx, "layer domain");
    svam_mesh_bbox(outline, b);
    grow = 0.01 * sqrt((b[3] - b[0]) * (b[3] - b[0]) + (b[4] - b[1]) * (b[4] - b[1]) +
                       (b[5] - b[2]) * (b[5] - b[2]));
    for (k = 0; k < 3; k++)
        b[k] -= grow, b[k + 3] += grow;
    for (t = 0; t < tm->nt; t++) {
        double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
        int j;
        for (j = 0; j < 4; j++)
            for (k = 0; k < 3; k++) {
                double x = tm->V[3 * tm->T[4 * t + j] + k];
                lo[k] = x < lo[k] ? x : lo[k];
                hi[k] = x > hi[k] ? x : hi[k];
            }
        mask[t] = lo[0] <= b[3] && hi[0] >= b[0] && lo[1] <= b[4] && hi[1] >= b[1] &&
                  lo[2] <= b[5] && hi[2] >= b[2];
    }
    *out = mask;
    return SVAM_OK;
}

/* ---- stage "float rounding": coordinates a binary STL keeps ---------------------------
 * Rounding the exact result to floats can fold a sliver that is thinner than a float step
 * (seen where layers meet the outline's faces at grazing angles, edges of ~1e-4 mm), and
 * the clip can leave two sheets touching at a point (a layer tip snapped onto an outline
 * face). svam_mesh_round_float32 rounds both solids together, gives touching sheets
 * vertices of their own and collapses the edges of what folds, checking exactly; if that
 * cannot make them valid, the doubles stay and the report warns. With float_output = 0,
 * svam_mesh_separate_touching_sheets does the same in doubles, and a failure is an error.
 * *checked = 1 when the solids passed that exact check. */
static svam_status make_solids_safe(svam_ctx *ctx, svam_mesh mat[2], svam_report *rep,
                                    int to_float, int *checked)
{
    const char *what = to_float ? "float32 rounding" : "exact doubles";
    svam_round_report rr;
    svam_status st;
    *checked = 0;
    svam_round_report_init(&rr);
    st = to_float ? svam_mesh_round_float32(ctx, mat, 2, &rr)
                  : svam_mesh_separate_touching_sheets(ctx, mat, 2, &rr);
    if (st == SVAM_E_GEOMETRY && to_float) {
        svam__log(ctx, 1, "%s", ctx->message);
        svam__report_warn(rep, "float32 rounding would break the solids: coordinates kept as "
                               "doubles (binary STL will round them)");
        return SVAM_OK;
    }
    if (st == SVAM_E_GEOMETRY)
        return svam__fail(ctx, SVAM_E_INTERNAL, "the materials failed their final check: %s "
                          "(please report this input)", ctx->message);
    if (st == SVAM_OK && rr.edges_collapsed)
        svam__log(ctx, 0, "%s: %lu tiny edges collapsed in %lu passes", what,
                  (unsigned long)rr.edges_collapsed, (unsigned long)rr.passes);
    if (st == SVAM_OK && rr.sheets_separated)
        svam__log(ctx, 0, "%s: %lu sheets that touched another at one point (a surface "
                  "snapped onto another) moved 4 %s steps off it", what,
                  (unsigned long)rr.sheets_separated, to_float ? "float" : "double");
    if (st == SVAM_OK && rr.edge_copies_moved)
        svam__log(ctx, 0, "%s: %lu vertices of sheets that touched another along edges moved "
                  "a few %s steps into their own solid", what,
                  (unsigned long)rr.edge_copies_moved, to_float ? "float" : "double");
    if (st == SVAM_OK && rr.vertices_nudged)
        svam__log(ctx, 0, "%s: %lu vertices moved to a neighbouring float point (their "
                  "rounding turned a sliver over)", what, (unsigned long)rr.vertices_nudged);
    *checked = st == SVAM_OK;
    return st;
}

/* Both materials came out empty: the components cover the outline. Name the one that
 * holds a point of the outline (a vertex, by winding number), if one does. */
static svam_status nothing_to_fill(svam_ctx *ctx, const svam_input *comps, size_t n,
                                   const svam_mesh *outline)
{
    char what[160];
    size_t c;
    for (c = 0; c < n && outline->nv; c++)
        if (svam_mesh_winding_number(comps[c].mesh, outline->V) > 0.5) {
            svam__component_label(comps, c, what, sizeof what);
            return svam__fail(ctx, SVAM_E_GEOMETRY, "%s covers the outline: nothing is left to "
                              "fill (the outline must be larger than the components)", what);
        }
    return svam__fail(ctx, SVAM_E_GEOMETRY, "the components cover the outline: nothing is left "
                      "to fill");
}

/* ---- the whole pipeline ------------------------------------------------------------ */

typedef struct pipeline {
    svam_cells cells;
    svam__plc plc;
    svam_layers_result layers;
    uint8_t *fixed;
    uint8_t *in_domain;
    svam__levels levels;
    svam_mesh box_outline;
    svam__limits limits;
} pipeline;

static void pipeline_free(svam_ctx *ctx, pipeline *p)
{
    svam_cells_free(ctx, &p->cells);
    svam__plc_free(ctx, &p->plc);
    svam_layers_result_free(ctx, &p->layers);
    svam__free(ctx, p->fixed);
    svam__free(ctx, p->in_domain);
    svam__levels_free(ctx, &p->levels);
    svam_mesh_free(ctx, &p->box_outline);
}

static svam_status count_shells(svam_ctx *ctx, const svam_mesh *m, size_t *shells)
{
    svam_mesh_report r;
    svam_diagnose_options d;
    svam_status st;
    svam_diagnose_options_init(&d);
    d.skip_self_intersections = 1;
    *shells = 0;
    if (m->nt == 0)
        return SVAM_OK;
    st = svam_mesh_diagnose(ctx, m, &d, &r);
    if (!st)
        *shells = r.shells;
    return st;
}

/* The Boolean's own automatic step for the box lo..hi (0 for an empty or flat box: the
 * Boolean then chooses). */
static double grid_step_for_box(const double lo[3], const double hi[3])
{
    double ext = 0;
    int k;
    for (k = 0; k < 3; k++)
        if (hi[k] - lo[k] > ext)
            ext = hi[k] - lo[k];
    return svam_csg_grid_step(ext);
}

static void box_include(double lo[3], double hi[3], const double b[6])
{
    int k;
    for (k = 0; k < 3; k++) {
        lo[k] = b[k] < lo[k] ? b[k] : lo[k];
        hi[k] = b[k + 3] > hi[k] ? b[k + 3] : hi[k];
    }
}

/* The snapping step of the Boolean: one for both materials, so that their shared faces
 * snap alike. */
static double common_grid_step(const svam_mesh *m1, const svam_mesh *m2, const svam_mesh *outline)
{
    const svam_mesh *ms[3];
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    int i;
    ms[0] = m1, ms[1] = m2, ms[2] = outline;
    for (i = 0; i < 3; i++) {
        double b[6];
        if (!ms[i] || ms[i]->nt == 0)
            continue;
        svam_mesh_bbox(ms[i], b);
        box_include(lo, hi, b);
    }
    return grid_step_for_box(lo, hi);
}

/* How far level crossings are kept from tet vertices (svam_layers_options.level_clearance):
 * eight steps of the coarsest grid the clip can use (the tets hold both materials, so
 * their box bounds the materials' box), so two sheets that pass a saddle vertex of u on
 * either side stay several steps apart when the clip snaps them. */
static double layer_clearance(const svam_tetmesh *tm, const svam_mesh *outline)
{
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    size_t i;
    int k;
    for (i = 0; i < tm->nv; i++)
        for (k = 0; k < 3; k++) {
            double x = tm->V[3 * i + k];
            lo[k] = x < lo[k] ? x : lo[k];
            hi[k] = x > hi[k] ? x : hi[k];
        }
    if (outline && outline->nt) {
        double b[6];
        svam_mesh_bbox(outline, b);
        box_include(lo, hi, b);
    }
    return 8.0 * grid_step_for_box(lo, hi);
}

/* solid ∩ outline, in exact doubles (stage 6b rounds the materials for STL). */
static svam_status clip_to_outline(svam_ctx *ctx, const svam_mesh *solid,
                                   const svam_mesh *outline, double grid_step, svam_mesh *out)
{
    svam_csg_options co;
    svam_csg_result cr;
    svam_status st;
    if (solid->nt == 0)
        return svam_mesh_copy(ctx, solid, out);
    svam_csg_options_init(&co);
    co.grid_step = grid_step;
    st = svam_csg_boolean(ctx, solid, outline, SVAM_CSG_INTERSECTION, &co, &cr);
    if (st)
        return st;
    *out = cr.mesh;
    memset(&cr.mesh, 0, sizeof cr.mesh);
    svam_csg_result_free(ctx, &cr);
    return SVAM_OK;
}

/* Σ V(component ∩ outline), each clipped on the materials' grid where it fits (so that
 * the outline's faces move as they moved for the materials), else on its own. */
static svam_status components_in_outline_volume(svam_ctx *ctx, const svam_input *comps,
                                                size_t n, const svam_mesh *outline,
                                                double grid_step, double *vol)
{
    size_t c;
    *vol = 0;
    for (c = 0; c < n; c++) {
        svam_mesh clipped = {0};
        svam_status st = clip_to_outline(ctx, comps[c].mesh, outline, grid_step, &clipped);
        if (st == SVAM_E_LIMIT)
            st = clip_to_outline(ctx, comps[c].mesh, outline, 0, &clipped);
        if (st)
            return st;
        *vol += svam_mesh_volume(&clipped);
        svam_mesh_free(ctx, &clipped);
    }
    return SVAM_OK;
}

static svam_status check_output(svam_ctx *ctx, const svam_mesh *m, const char *name)
{
    svam_mesh_report r;
    char buf[200];
    svam_status st;
    if (m->nt == 0)
        return SVAM_OK;
    st = svam_mesh_diagnose(ctx, m, NULL, &r);
    if (st)
        return st;
    if (!svam_mesh_report_is_solid(&r)) {
        svam_mesh_report_describe(&r, buf, sizeof buf);
        return svam__fail(ctx, SVAM_E_INTERNAL,
                          "%s failed its final check: %s (please report this input)", name,
                          buf);
    }
    return SVAM_OK;
}

/* ---- stages 3-4: tet mesh and field, adapted to the tolerance ---------------------- */

/* Free vertices for the next TetGen run, after the PLC's own: every interior vertex of
 * the last mesh (so the next mesh is at least as fine anywhere) and the midpoints of the
 * edges the adaptation splits. TetGen meshes them in as they are. */
typedef struct mesh_seeds {
    svam__vec points; /* doubles, #n×3 */
} mesh_seeds;

static svam_status mesh_seeds_update(svam_ctx *ctx, const svam_tetmesh *tm, size_t nplc,
                                     const svam__adapt_step *step, mesh_seeds *ms)
{
    uint8_t *interior = (uint8_t *)svam__calloc(ctx, tm->nv ? tm->nv : 1, 1);
    svam_status st = SVAM_OK;
    size_t i;
    if (!interior)
        return svam__nomem(ctx, "mesh refinement");
    for (i = 0; i < 4 * tm->nt; i++)
        interior[tm->T[i]] = 1;
    for (i = 0; i < 3 * tm->nf; i++) /* TetGen crashes on a free vertex lying on a facet */
        interior[tm->F[i]] = 0;
    ms->points.len = 0;
    for (i = nplc; i < tm->nv && !st; i++)
        if (interior[i])
            st = svam__vec_push(ctx, &ms->points, tm->V + 3 * i, 3);
    if (!st)
        st = svam__vec_push(ctx, &ms->points, step->points.data, step->points.len);
    svam__free(ctx, interior);
    return st;
}

/* One TetGen run over the PLC (with the free vertices of ms when it is not NULL), the
 * cell of each tet, the boundary values and the Laplace solve, into res->tets,
 * res->tet_cell, res->u and p->fixed. */
static svam_status mesh_and_solve(svam_ctx *ctx, const svam_input *comps, size_t n,
                                  const svam_options *o, pipeline *p, const mesh_seeds *ms,
                                  svam_result *res)
{
    svam__vec allV;
    svam_report *rep = &res->report;
    svam_tet_options to;
    svam_solver_options so;
    svam_solver_report sr;
    svam_plc plc;
    svam__facet_names fn;
    double t = now_seconds(), side;
    svam_status st;
    memset(&plc, 0, sizeof plc);
    plc.V = (const double *)p->plc.V.data;
    plc.nv = p->plc.V.len / 3;
    plc.T = (const uint32_t *)p->plc.T.data;
    plc.nt = p->plc.T.len / 3;
    plc.marker = (const int32_t *)p->plc.marker.data;
    plc.holes = (const double *)p->plc.holes.data;
    plc.nholes = p->plc.holes.len / 3;
    svam__vec_init(&allV, sizeof(double));
    if (ms) { /* the PLC's vertices, then the free ones */
        st = svam__vec_push(ctx, &allV, plc.V, 3 * plc.nv);
        if (!st)
            st = svam__vec_push(ctx, &allV, ms->points.data, ms->points.len);
        if (st) {
            svam__vec_free(ctx, &allV);
            return st;
        }
        plc.V = (const double *)allV.data;
        plc.nv = allV.len / 3;
    }
    svam_tet_options_init(&to);
    to.radius_edge_ratio = o->quality;
    side = p->cells.box[3] - p->cells.box[0];
    to.max_volume = pow(side / AUTO_BOX_EDGE_DIVISOR, 3) / REGULAR_TET_VOLUME_DIVISOR;
    if (o->mesh_size > 0)
        to.max_volume = pow(o->mesh_size * MESH_SIZE_TO_LARGEST_EDGE, 3) /
                        REGULAR_TET_VOLUME_DIVISOR;
    to.max_tets = o->max_tets ? o->max_tets : SVAM_TET_DEFAULT_MAX_TETS;
    to.max_seconds = SVAM_GENERATE_TETGEN_MAX_SECONDS; /* a runaway refinement: an error */
    fn.comps = comps, fn.cells = &p->cells, fn.marker = plc.marker;
    to.describe_facet = svam__describe_plc_facet, to.describe_user = &fn;
    st = svam__limits_before_tetgen(&p->limits, p->cells.box, comps, n, &to);
    if (!st)
        st = svam__limits_after_tetgen(&p->limits,
                                       svam_tet_mesh_plc(ctx, &plc, &to, &res->tets),
                                       res->tets.nt);
    svam__vec_free(ctx, &allV);
    if (st)
        return st;
    rep->tet_vertices = res->tets.nv;
    rep->tets = res->tets.nt;
    st = svam__plc_tet_cells(ctx, &res->tets, &p->plc, n, &res->tet_cell);
    if (st)
        return st;
    rep->t_tetgen += now_seconds() - t;
    if ((st = svam__progress(ctx, "tetgen", 1.0)))
        return st;

    t = now_seconds();
    st = svam__plc_dirichlet(ctx, &res->tets, &p->fixed, &res->u);
    if (st)
        return st;
    svam_solver_options_init(&so);
    so.rel_tol = o->solver_tol;
    so.max_iter = LAPLACE_MAX_ITERATIONS;
    svam_solver_report_init(&sr);
    st = svam_fem_solve_laplace(ctx, &res->tets, p->fixed, res->u, &so, &sr);
    if (st)
        return st;
    rep->unknowns = sr.unknowns;
    rep->cg_iterations = sr.iterations;
    rep->cg_residual = sr.rel_residual;
    rep->t_fem += now_seconds() - t;
    return SVAM_OK;
}

/* Which tets the layers can be kept in: near the outline, or all without one. */
static svam_status outline_reach(svam_ctx *ctx, const svam_tetmesh *tm, const svam_mesh *outline,
                                 uint8_t **mask)
{
    if (outline)
        return tets_near_outline(ctx, tm, outline, mask);
    *mask = (uint8_t *)svam__malloc(ctx, tm->nt ? tm->nt : 1);
    if (!*mask)
        return svam__nomem(ctx, "layer domain");
    memset(*mask, 1, tm->nt);
    return SVAM_OK;
}

/* Drop the mesh and field of one pass. */
static void drop_pass(svam_ctx *ctx, pipeline *p, svam_result *res)
{
    svam_tetmesh_free(ctx, &res->tets);
    svam__free(ctx, res->u);
    svam__free(ctx, res->tet_cell);
    svam__free(ctx, p->fixed);
    svam__free(ctx, p->in_domain);
    res->u = NULL, res->tet_cell = NULL, p->fixed = NULL, p->in_domain = NULL;
}

/* The last good meshing and its field, kept while the next one is made: when TetGen
 * fails on a refined PLC (it can on one with hundreds of thousands of free vertices where
 * the first meshings went through), the run goes on with the last good one. */
typedef struct held_pass {
    svam_tetmesh tets;
    double *u;
    int32_t *tet_cell;
    uint8_t *fixed, *in_domain;
    size_t tet_vertices, ntets, unknowns;
    int cg_iterations;
    double cg_residual;
    int held;
} held_pass;

static void hold_pass(pipeline *p, svam_result *res, held_pass *h)
{
    const svam_report *rep = &res->report;
    h->tets = res->tets, h->u = res->u, h->tet_cell = res->tet_cell;
    h->fixed = p->fixed, h->in_domain = p->in_domain;
    h->tet_vertices = rep->tet_vertices, h->ntets = rep->tets, h->unknowns = rep->unknowns;
    h->cg_iterations = rep->cg_iterations, h->cg_residual = rep->cg_residual;
    h->held = 1;
    memset(&res->tets, 0, sizeof res->tets);
    res->u = NULL, res->tet_cell = NULL, p->fixed = NULL, p->in_domain = NULL;
}

static void restore_pass(svam_ctx *ctx, pipeline *p, svam_result *res, held_pass *h)
{
    svam_report *rep = &res->report;
    drop_pass(ctx, p, res); /* what the failed meshing left */
    res->tets = h->tets, res->u = h->u, res->tet_cell = h->tet_cell;
    p->fixed = h->fixed, p->in_domain = h->in_domain;
    rep->tet_vertices = h->tet_vertices, rep->tets = h->ntets, rep->unknowns = h->unknowns;
    rep->cg_iterations = h->cg_iterations, rep->cg_residual = h->cg_residual;
    h->held = 0;
}

static void free_held(svam_ctx *ctx, held_pass *h)
{
    if (!h->held)
        return;
    svam_tetmesh_free(ctx, &h->tets);
    svam__free(ctx, h->u);
    svam__free(ctx, h->tet_cell);
    svam__free(ctx, h->fixed);
    svam__free(ctx, h->in_domain);
    h->held = 0;
}

static svam_status mesh_and_solve_to_tolerance(svam_ctx *ctx, const svam_input *comps, size_t n,
                                               const svam_mesh *outline, const svam_options *o,
                                               pipeline *p, svam_result *res)
{
    svam_report *rep = &res->report;
    mesh_seeds ms;
    held_pass held;
    svam_status st;
    double last_over_volume = 0, next_tets;
    size_t max_tets = o->max_tets ? o->max_tets : SVAM_TET_DEFAULT_MAX_TETS;
    int pass, done = 0, too_many;
    svam__vec_init(&ms.points, sizeof(double));
    memset(&held, 0, sizeof held);
    for (pass = 1;; pass++) {
        svam__adapt_step step;
        size_t t;
        st = mesh_and_solve(ctx, comps, n, o, p, pass > 1 ? &ms : NULL, res);
        if (st == SVAM_E_TETGEN && held.held) {
            svam__log(ctx, 1, "mesh pass %d: %s", pass, ctx->message);
            restore_pass(ctx, p, res, &held);
            svam__report_warn(rep, "TetGen failed on meshing %d (the refined PLC, see the "
                              "log): the layers come from meshing %d, estimated within "
                              "%.3g mm", pass, pass - 1, rep->interface_error);
            st = SVAM_OK;
            break;
        }
        free_held(ctx, &held);
        if (!st)
            st = outline_reach(ctx, &res->tets, outline, &p->in_domain);
        if (st)
            break;
        rep->mesh_passes = pass;
        rep->tets_inside = 0;
        for (t = 0; t < res->tets.nt; t++)
            rep->tets_inside += p->in_domain[t] != 0;
        rep->tets_outside = res->tets.nt - rep->tets_inside;
        if (!(o->tolerance > 0))
            break;
        st = svam__adapt_refine(ctx, &res->tets, res->u, p->fixed, res->tet_cell,
                               p->in_domain, o->tolerance,
                               1.0 - SVAM__ADAPT_WALL_BAND / o->layers, &step);
        if (st)
            break;
        rep->interface_error = step.max_error;
        rep->interface_over_fraction =
            step.counted_volume > 0 ? step.over_volume / step.counted_volume : 0;
        /* tets grow about like vertices, and TetGen's quality refinement adds some */
        next_tets = (double)res->tets.nt * SVAM__ADAPT_GROWTH *
                    (1.0 + (double)(step.points.len / 3) / (double)res->tets.nv);
        too_many = next_tets > 0.5 * (double)max_tets;
        done = step.over == 0 || pass == SVAM_MAX_MESH_PASSES || too_many ||
               (pass > 1 && step.over_volume > SVAM__ADAPT_STALL * last_over_volume);
        last_over_volume = step.over_volume;
        if (done) {
            if (step.over && too_many)
                svam__report_warn(rep, "interfaces estimated beyond the tolerance %.3g mm "
                                  "(up to %.3g mm) after %d meshings: the next would need "
                                  "about %.3g tets, more than half of max_tets %lu",
                                  o->tolerance, step.max_error, pass, next_tets,
                                  (unsigned long)max_tets);
            else if (step.over)
                svam__report_warn(rep, "interfaces estimated beyond the tolerance %.3g mm "
                                  "(up to %.3g mm) in %.2g%% of the volume near the outline "
                                  "after %d meshings", o->tolerance, step.max_error,
                                  100 * rep->interface_over_fraction, pass);
        } else {
            svam__log(ctx, 0, "mesh pass %d: %lu tets, %lu of %lu near the outline estimated "
                      "beyond %g mm (largest %.3g mm): refining with %lu new vertices "
                      "(about %.3g tets)", pass, (unsigned long)res->tets.nt,
                      (unsigned long)step.over, (unsigned long)step.counted, o->tolerance,
                      step.max_error, (unsigned long)(step.points.len / 3), next_tets);
            st = mesh_seeds_update(ctx, &res->tets, p->plc.V.len / 3, &step, &ms);
        }
        svam__vec_free(ctx, &step.points);
        if (st || done)
            break;
        hold_pass(p, res, &held);
    }
    free_held(ctx, &held);
    svam__vec_free(ctx, &ms.points);
    return st;
}

static svam_status run(svam_ctx *ctx, const svam_input *comps, size_t n,
                       const svam_mesh *outline, const svam_options *o, pipeline *p,
                       svam_result *res)
{
    svam_report *rep = &res->report;
    svam_cells_options co;
    svam_layers_options lo;
    svam_mesh *meshes = NULL;
    const char **names = NULL; /* the cells stage's messages name the components */
    double t0 = now_seconds(), t, grid;
    svam_status st;
    size_t c;
    int k, checked = 0;

    /* 1. validate */
    st = validate_inputs(ctx, comps, n, outline);
    if (st)
        return st;
    rep->components = n;
    rep->t_validate = now_seconds() - t0;

    /* 2. Voronoi cells */
    t = now_seconds();
    meshes = (svam_mesh *)svam__malloc_array(ctx, n, sizeof *meshes);
    names = (const char **)svam__malloc_array(ctx, n, sizeof *names);
    if (!meshes || !names) {
        svam__free(ctx, meshes);
        svam__free(ctx, (void *)names);
        return svam__nomem(ctx, "component list");
    }
    for (c = 0; c < n; c++)
        meshes[c] = *comps[c].mesh, names[c] = comps[c].name;
    svam_cells_options_init(&co);
    co.names = names;
    co.box_scale = o->box_scale;
    co.spacing = o->spacing;
    co.max_sites = svam__limits_max_sites(&p->limits, co.max_sites ? co.max_sites : SVAM_CELLS_DEFAULT_MAX_SITES);
    if (outline) {
        co.has_extra_bbox = 1;
        svam_mesh_bbox(outline, co.extra_bbox);
    }
    st = svam_voronoi_cells(ctx, meshes, n, &co, &p->cells);
    if (!st) /* tiny Voronoi edges would make TetGen crawl */
        st = svam_cells_clean(ctx, &p->cells, meshes, n, NULL, NULL);
    svam__free(ctx, meshes);
    svam__free(ctx, (void *)names);
    st = svam__limits_after_cells(&p->limits, st);
    if (st)
        return st;
    rep->sites = p->cells.nsites;
    rep->delaunay_tets = p->cells.ntets;
    rep->cell_triangles = p->cells.nt;
    rep->spacing_used = p->cells.spacing;
    memcpy(rep->box, p->cells.box, sizeof rep->box);
    rep->t_cells = now_seconds() - t;
    if ((st = svam__progress(ctx, "cells", 1.0)))
        return st;

    /* 3-4. tet mesh of the box minus the components and the Laplace field on it
     * (u = 0 on components, 1 on cell walls), refined where the layers are kept until
     * the interfaces are within the tolerance */
    st = svam__plc_build(ctx, comps, n, &p->cells, &p->plc);
    if (st)
        return st;
    st = mesh_and_solve_to_tolerance(ctx, comps, n, outline, o, p, res);
    if (st)
        return st;

    /* 5. layers */
    t = now_seconds();
    svam_layers_options_init(&lo);
    lo.fill = o->fill;
    if (outline)
        lo.tet_in_domain = p->in_domain;
    st = svam__layer_levels(ctx, &res->tets, res->u, res->tet_cell, outline, p->in_domain, o,
                            &p->levels);
    if (st)
        return st;
    lo.nlevels = p->levels.nlevels;
    lo.layers = p->levels.layers;
    rep->layers_used = p->levels.layers;
    lo.levels = p->levels.levels;
    lo.neighbors = res->tets.N;
    lo.level_clearance = layer_clearance(&res->tets, outline);
    st = svam_layers_build(ctx, &res->tets, p->levels.field, &lo, &p->layers);
    if (st)
        return st;
    if (p->layers.values_cleared)
        svam__log(ctx, 0, "layers: %zu field values moved within their band so that "
                  "no level crosses a tet edge closer than %g to a vertex",
                  p->layers.values_cleared, lo.level_clearance);
    rep->t_layers = now_seconds() - t;
    if ((st = svam__progress(ctx, "layers", 1.0)))
        return st;

    /* 6. clip to the outline */
    t = now_seconds();
    if (!outline) { /* no outline: the bounding box is the outline */
        double size[3];
        svam_placement pl;
        memset(&pl, 0, sizeof pl);
        for (k = 0; k < 3; k++) {
            size[k] = p->cells.box[k + 3] - p->cells.box[k];
            pl.translate[k] = 0.5 * (p->cells.box[k + 3] + p->cells.box[k]);
        }
        st = svam_shape_box(ctx, size, &pl, &p->box_outline);
        if (st)
            return st;
        outline = &p->box_outline;
    }
    st = svam__limits_before_clip(&p->limits, res->tets.nt,
                                  p->layers.material[0].nt + p->layers.material[1].nt);
    if (st)
        return st;
    grid = common_grid_step(&p->layers.material[0], &p->layers.material[1], outline);
    svam__log(ctx, 0, "clip: snapping grid step %.3g", grid);
    for (k = 0; k < 2; k++) {
        st = clip_to_outline(ctx, &p->layers.material[k], outline, grid, &res->material[k]);
        if (st)
            return st;
        if ((st = svam__progress(ctx, "clip", 0.5 * (k + 1))))
            return st;
    }
    rep->t_clip = now_seconds() - t;
    if (res->material[0].nt == 0 && res->material[1].nt == 0)
        return nothing_to_fill(ctx, comps, n, outline);

    /* 7. round (counted with the check it includes), check and report */
    t = now_seconds();
    if (o->float_output || o->check_outputs)
        st = make_solids_safe(ctx, res->material, rep, o->float_output, &checked);
    if (st)
        return st;
    for (k = 0; k < 2; k++) {
        if (o->check_outputs && !checked) {
            st = check_output(ctx, &res->material[k], k ? "material_2" : "material_1");
            if (st)
                return st;
        }
        rep->volume[k] = svam_mesh_volume(&res->material[k]);
        rep->output_triangles[k] = res->material[k].nt;
        st = count_shells(ctx, &res->material[k], &rep->output_shells[k]);
        if (st)
            return st;
    }
    st = components_in_outline_volume(ctx, comps, n, outline, grid,
                                      &rep->volume_components);
    if (st)
        return st;
    /* The clip moved the outline's faces onto its grid (by up to half a step): the
       materials fill that outline, so the balance is taken against it; against the
       given outline it would measure the snapping of its faces, not a gap or an overlap. */
    rep->grid_step = grid;
    rep->volume_outline = svam_mesh_volume(outline);
    st = svam_csg_snapped_volume(ctx, outline, grid, &rep->volume_outline_on_grid);
    if (st)
        return st;
    rep->volume_error = fabs(rep->volume[0] + rep->volume[1] + rep->volume_components -
                             rep->volume_outline_on_grid) / rep->volume_outline_on_grid;
    rep->fill_measured = rep->volume[0] + rep->volume[1] > 0
                             ? rep->volume[0] / (rep->volume[0] + rep->volume[1])
                             : 0;
    st = svam__report_layers(ctx, &res->tets, p->levels.field, p->layers.levels,
                             p->layers.nlevels, p->levels.inside_volume, p->levels.whole,
                             outline, o, rep);
    if (st)
        return st;
    if (rep->volume_error > 1e-6)
        svam__report_warn(rep, "volume balance off by %.3g (relative)", rep->volume_error);
    if (rep->unknowns < FEW_UNKNOWNS_PER_COMPONENT * n)
        svam__report_warn(rep, "only %lu Laplace unknowns for %lu components: the layers "
                          "follow single tets, not the field (a --tolerance above 0 "
                          "refines the mesh)", (unsigned long)rep->unknowns, (unsigned long)n);
    rep->t_check = now_seconds() - t;
    rep->t_total = now_seconds() - t0;
    return svam__progress(ctx, "check", 1.0);
}

svam_status svam_generate(svam_ctx *ctx, const svam_input *components, size_t n,
                          const svam_mesh *outline, const svam_options *opt,
                          svam_result *out)
{
    svam_options defaults;
    svam_ctx work; /* the run's own context: the caller's callbacks and message stay theirs */
    pipeline p;
    svam__repaired rp;
    svam_status st;
    memset(out, 0, sizeof *out);
    memset(&p, 0, sizeof p);
    memset(&rp, 0, sizeof rp);
    out->report.struct_size = sizeof out->report;
    if (!opt) {
        svam_options_init(&defaults);
        opt = &defaults;
    }
    st = svam__ctx_check(ctx);
    if (!st)
        st = check_options(ctx, opt);
    if (!st) {
        work = *ctx;
        /* the components the repair option fixed (repair_inputs.c) */
        st = svam__repair_inputs(&work, components, n, opt, &out->report, &rp);
        if (!st) {
            svam__limits_begin(&p.limits, &work, opt);
            st = svam__limits_end(&p.limits, run(&work, rp.inputs ? rp.inputs : components, n,
                                                 outline, opt, &p, out));
        }
        svam__repaired_free(&work, &rp);
        pipeline_free(&work, &p);
        if (st)
            memcpy(ctx->message, work.message, sizeof ctx->message);
    }
    if (st)
        svam_result_free(ctx, out);
    return st;
}

void svam_result_free(svam_ctx *ctx, svam_result *res)
{
    if (!res)
        return;
    svam_mesh_free(ctx, &res->material[0]);
    svam_mesh_free(ctx, &res->material[1]);
    svam_tetmesh_free(ctx, &res->tets);
    svam__free(ctx, res->u);
    svam__free(ctx, res->tet_cell);
    memset(res, 0, sizeof *res);
}
