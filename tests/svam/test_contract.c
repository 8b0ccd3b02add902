/* tests/svam/test_contract.c — what common.h promises an embedder, checked through every
 * module: a context with a partly filled allocator or a foreign struct_size is refused
 * with SVAM_E_INVALID_ARG (never a call through a NULL function); every options struct
 * is refused or accepted by the one struct_size rule; svam_generate leaves the caller's
 * context as it was; the pipeline's grid step is one the Boolean accepts. */
#include "harness.h"
#include "svam/svam.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

static void *plain_malloc(void *user, size_t n) { (void)user; return malloc(n); }
static void *plain_realloc(void *user, void *p, size_t n) { (void)user; return realloc(p, n); }
static void plain_free(void *user, void *p) { (void)user; free(p); }

static void unit_box(svam_ctx *ctx, double x, double side, svam_mesh *out)
{
    double size[3];
    svam_placement p;
    size[0] = size[1] = size[2] = side;
    memset(&p, 0, sizeof p);
    p.translate[0] = x;
    CHECK_STATUS(svam_shape_box(ctx, size, &p, out), SVAM_OK);
}

/* The calls a partly filled allocator must not crash: each allocates. */
static void check_refused(svam_ctx *bad, const svam_mesh *box, const svam_mesh *box2,
                          const char *which)
{
    svam_mesh_report rep;
    svam_mesh copy;
    svam_csg_result cr;
    svam_input in[2];
    svam_result res;
    static const char stl[] = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                              "vertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    CHECK_MSG(svam_mesh_diagnose(bad, box, NULL, &rep) == SVAM_E_INVALID_ARG, "%s", which);
    CHECK_MSG(strstr(bad->message, "svam_ctx") != NULL, "%s: %s", which, bad->message);
    CHECK_MSG(svam_mesh_copy(bad, box, &copy) == SVAM_E_INVALID_ARG, "%s", which);
    CHECK_MSG(svam_csg_boolean(bad, box, box2, SVAM_CSG_UNION, NULL, &cr) == SVAM_E_INVALID_ARG,
              "%s", which);
    CHECK_MSG(svam_io_read_mesh_memory(bad, stl, sizeof stl - 1, "t.stl", SVAM_FORMAT_AUTO, NULL,
                                       &copy) == SVAM_E_INVALID_ARG, "%s", which);
    in[0].mesh = box, in[0].name = "a";
    in[1].mesh = box2, in[1].name = "b";
    CHECK_MSG(svam_generate(bad, in, 2, NULL, NULL, &res) == SVAM_E_INVALID_ARG, "%s", which);
    CHECK_MSG(res.material[0].nt == 0 && res.material[1].nt == 0, "%s", which);
}

TEST(contract_partly_filled_allocator_is_refused_by_every_call)
{
    svam_ctx ctx, bad;
    svam_mesh box, box2;
    int mask;
    svam_ctx_init(&ctx);
    unit_box(&ctx, 0, 1, &box);
    unit_box(&ctx, 3, 1, &box2);
    /* every combination but none and all: 6 partial allocators, malloc_fn + free_fn
     * (no realloc_fn) the one that used to crash in svam_mesh_diagnose */
    for (mask = 1; mask < 7; mask++) {
        char which[64];
        svam_ctx_init(&bad);
        bad.allocator.malloc_fn = mask & 1 ? plain_malloc : NULL;
        bad.allocator.realloc_fn = mask & 2 ? plain_realloc : NULL;
        bad.allocator.free_fn = mask & 4 ? plain_free : NULL;
        snprintf(which, sizeof which, "malloc %d realloc %d free %d", mask & 1, !!(mask & 2),
                 !!(mask & 4));
        check_refused(&bad, &box, &box2, which);
    }
    svam_mesh_free(&ctx, &box);
    svam_mesh_free(&ctx, &box2);
}

TEST(contract_context_struct_size_is_checked)
{
    static const size_t sizes[] = {0, sizeof(svam_ctx) - 1, sizeof(svam_ctx) + 8};
    svam_ctx ctx, bad;
    svam_mesh box, box2;
    svam_mesh_report rep;
    size_t i;
    svam_ctx_init(&ctx);
    unit_box(&ctx, 0, 1, &box);
    unit_box(&ctx, 3, 1, &box2);
    for (i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        bad = ctx;
        bad.struct_size = sizes[i];
        check_refused(&bad, &box, &box2, "struct_size");
        CHECK(strstr(bad.message, "struct_size") != NULL);
    }
    /* the full allocator and the C library's are both fine */
    bad = ctx;
    bad.allocator.malloc_fn = plain_malloc, bad.allocator.realloc_fn = plain_realloc;
    bad.allocator.free_fn = plain_free;
    CHECK_STATUS(svam_mesh_diagnose(&bad, &box, NULL, &rep), SVAM_OK);
    CHECK_STATUS(svam_mesh_diagnose(&ctx, &box, NULL, &rep), SVAM_OK);
    svam_mesh_free(&ctx, &box);
    svam_mesh_free(&ctx, &box2);
}

/* ---- the one struct_size rule ------------------------------------------------------ */

/* What each options struct's function needs: a scene of two boxes, a single tet. */
typedef struct scene {
    svam_ctx *ctx;
    svam_mesh box, box2, outline;
    svam_tetmesh tet;
    double u[4];
    svam_cells cells;
} scene;

typedef struct options_case {
    const char *name;   /* the struct's type name, which the message must carry */
    size_t size;        /* its sizeof */
    void (*init)(void *opt);
    svam_status (*call)(scene *s, const void *opt);
} options_case;

static void init_options(void *o) { svam_options_init((svam_options *)o); }
static void init_csg(void *o) { svam_csg_options_init((svam_csg_options *)o); }
static void init_solver(void *o) { svam_solver_options_init((svam_solver_options *)o); }
static void init_read(void *o) { svam_read_options_init((svam_read_options *)o); }
static void init_layers(void *o) { svam_layers_options_init((svam_layers_options *)o); }
static void init_diagnose(void *o) { svam_diagnose_options_init((svam_diagnose_options *)o); }
static void init_repair(void *o) { svam_repair_options_init((svam_repair_options *)o); }
static void init_style(void *o) { svam_render_style_init((svam_render_style *)o); }
static void init_tet(void *o) { svam_tet_options_init((svam_tet_options *)o); }
static void init_delaunay(void *o) { svam_delaunay_options_init((svam_delaunay_options *)o); }
static void init_cells(void *o) { svam_cells_options_init((svam_cells_options *)o); }
static void init_clean(void *o)
{
    svam_cells_clean_options_init((svam_cells_clean_options *)o);
}

/* svam_generate with a component outside the outline: accepted options get as far as
 * validation (SVAM_E_GEOMETRY) without building anything. */
static svam_status call_generate(scene *s, const void *opt)
{
    svam_input in[2];
    svam_result r;
    svam_mesh far;
    svam_status st;
    unit_box(s->ctx, 100, 1, &far);
    in[0].mesh = &s->box, in[0].name = "a";
    in[1].mesh = &far, in[1].name = "far";
    st = svam_generate(s->ctx, in, 2, &s->outline, (const svam_options *)opt, &r);
    svam_result_free(s->ctx, &r);
    svam_mesh_free(s->ctx, &far);
    return st;
}

static svam_status call_csg(scene *s, const void *opt)
{
    svam_csg_result r;
    svam_status st = svam_csg_boolean(s->ctx, &s->box, &s->box2, SVAM_CSG_UNION,
                                      (const svam_csg_options *)opt, &r);
    svam_csg_result_free(s->ctx, &r);
    return st;
}

static svam_status call_solver(scene *s, const void *opt)
{
    static const uint8_t fixed[4] = {1, 1, 1, 0};
    double u[4] = {0, 0, 1, 0};
    return svam_fem_solve_laplace(s->ctx, &s->tet, fixed, u, (const svam_solver_options *)opt,
                                  NULL);
}

static svam_status call_read(scene *s, const void *opt)
{
    static const char stl[] = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                              "vertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
    svam_mesh m;
    svam_status st = svam_io_read_mesh_memory(s->ctx, stl, sizeof stl - 1, "t.stl",
                                              SVAM_FORMAT_AUTO, (const svam_read_options *)opt,
                                              &m);
    svam_mesh_free(s->ctx, &m);
    return st;
}

static svam_status call_layers(scene *s, const void *opt)
{
    svam_layers_result r;
    svam_status st = svam_layers_build(s->ctx, &s->tet, s->u, (const svam_layers_options *)opt,
                                       &r);
    svam_layers_result_free(s->ctx, &r);
    return st;
}

static svam_status call_diagnose(scene *s, const void *opt)
{
    svam_mesh_report r;
    return svam_mesh_diagnose(s->ctx, &s->box, (const svam_diagnose_options *)opt, &r);
}

static svam_status call_repair(scene *s, const void *opt)
{
    svam_mesh out;
    svam_status st = svam_mesh_repair(s->ctx, &s->box, (const svam_repair_options *)opt, &out,
                                      NULL);
    svam_mesh_free(s->ctx, &out);
    return st;
}

static svam_status call_style(scene *s, const void *opt)
{
    svam_render_layer layer;
    uint8_t *rgb = NULL;
    uint32_t w = 0, h = 0;
    svam_status st;
    memset(&layer, 0, sizeof layer);
    layer.mesh = &s->box;
    layer.rgb = 0x3366cc;
    st = svam_render_section_rgb(s->ctx, &layer, 1, 2, 0.0, (const svam_render_style *)opt,
                                 &rgb, &w, &h);
    svam_render_rgb_free(s->ctx, rgb);
    return st;
}

static svam_status call_tet(scene *s, const void *opt)
{
    svam_plc plc;
    svam_tetmesh out;
    svam_status st;
    memset(&plc, 0, sizeof plc);
    plc.V = s->box.V, plc.nv = s->box.nv, plc.T = s->box.T, plc.nt = s->box.nt;
    st = svam_tet_mesh_plc(s->ctx, &plc, (const svam_tet_options *)opt, &out);
    svam_tetmesh_free(s->ctx, &out);
    return st;
}

static svam_status call_delaunay(scene *s, const void *opt)
{
    svam_delaunay d;
    svam_status st = svam_delaunay3d(s->ctx, s->tet.V, 4, (const svam_delaunay_options *)opt, &d);
    svam_delaunay_free(s->ctx, &d);
    return st;
}

static svam_status call_cells(scene *s, const void *opt)
{
    svam_mesh comps[2];
    svam_cells c;
    svam_status st;
    comps[0] = s->box, comps[1] = s->box2;
    st = svam_voronoi_cells(s->ctx, comps, 2, (const svam_cells_options *)opt, &c);
    svam_cells_free(s->ctx, &c);
    return st;
}

static svam_status call_clean(scene *s, const void *opt)
{
    svam_mesh comps[2];
    comps[0] = s->box, comps[1] = s->box2;
    return svam_cells_clean(s->ctx, &s->cells, comps, 2, (const svam_cells_clean_options *)opt,
                            NULL);
}

#define CASE(type, init, call) { #type, sizeof(type), init, call }
static const options_case options_cases[] = {
    CASE(svam_options, init_options, call_generate),
    CASE(svam_csg_options, init_csg, call_csg),
    CASE(svam_solver_options, init_solver, call_solver),
    CASE(svam_read_options, init_read, call_read),
    CASE(svam_layers_options, init_layers, call_layers),
    CASE(svam_diagnose_options, init_diagnose, call_diagnose),
    CASE(svam_repair_options, init_repair, call_repair),
    CASE(svam_render_style, init_style, call_style),
    CASE(svam_tet_options, init_tet, call_tet),
    CASE(svam_delaunay_options, init_delaunay, call_delaunay),
    CASE(svam_cells_options, init_cells, call_cells),
    CASE(svam_cells_clean_options, init_clean, call_clean),
};

TEST(contract_every_options_struct_follows_the_one_struct_size_rule)
{
    static const double tet_v[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    static const uint32_t tet_t[4] = {0, 1, 2, 3};
    test_alloc ta;
    svam_ctx ctx;
    scene s;
    size_t i;
    memset(&ta, 0, sizeof ta);
    test_ctx_init(&ctx, &ta);
    memset(&s, 0, sizeof s);
    s.ctx = &ctx;
    unit_box(&ctx, -2, 1, &s.box);
    unit_box(&ctx, 2, 1, &s.box2);
    unit_box(&ctx, 0, 8, &s.outline);
    s.tet.V = (double *)tet_v, s.tet.T = (uint32_t *)tet_t, s.tet.nv = 4, s.tet.nt = 1;
    s.u[0] = 0, s.u[1] = 0.25, s.u[2] = 0.5, s.u[3] = 1;
    {
        svam_mesh comps[2];
        comps[0] = s.box, comps[1] = s.box2;
        CHECK_STATUS(svam_voronoi_cells(&ctx, comps, 2, NULL, &s.cells), SVAM_OK);
    }
    for (i = 0; i < sizeof options_cases / sizeof options_cases[0]; i++) {
        const options_case *c = &options_cases[i];
        /* room for a struct from a larger header */
        union { size_t size; double d; char bytes[512]; } buf;
        size_t tries[3];
        int k;
        CHECK(c->size + 16 <= sizeof buf);
        tries[0] = 0, tries[1] = c->size - sizeof(double), tries[2] = c->size + 8;
        for (k = 0; k < 3; k++) {
            memset(&buf, 0, sizeof buf);
            c->init(&buf);
            CHECK_MSG(buf.size == c->size, "%s_init sets struct_size", c->name);
            buf.size = tries[k];
            CHECK_MSG(c->call(&s, &buf) == SVAM_E_INVALID_ARG, "%s with struct_size %lu", c->name,
                      (unsigned long)tries[k]);
            CHECK_MSG(strstr(ctx.message, c->name) && strstr(ctx.message, "struct_size"),
                      "%s: message \"%s\"", c->name, ctx.message);
        }
        memset(&buf, 0, sizeof buf);
        c->init(&buf);
        ctx.message[0] = 0;
        {
            svam_status st = c->call(&s, &buf);
            CHECK_MSG(!strstr(ctx.message, "struct_size"), "%s accepted: %s (%s)", c->name,
                      svam_status_name(st), ctx.message);
            CHECK_MSG(st == (i == 0 ? SVAM_E_GEOMETRY : SVAM_OK), "%s accepted: %s (%s)", c->name,
                      svam_status_name(st), ctx.message);
            st = c->call(&s, NULL);
            CHECK_MSG(st == (i == 0 ? SVAM_E_GEOMETRY : SVAM_OK), "%s NULL: %s (%s)", c->name,
                      svam_status_name(st), ctx.message);
        }
    }
    svam_cells_free(&ctx, &s.cells);
    svam_mesh_free(&ctx, &s.box);
    svam_mesh_free(&ctx, &s.box2);
    svam_mesh_free(&ctx, &s.outline);
    CHECK_NO_LEAKS(&ta);
}

/* ---- svam_generate and the caller's context ---------------------------------------- */

typedef struct progress_log {
    const svam_ctx *ctx; /* the caller's context, watched during the call */
    int calls, swapped;  /* progress calls; calls that found ctx->progress changed */
} progress_log;

static int count_progress(void *user, const char *stage, double fraction)
{
    progress_log *log = (progress_log *)user;
    (void)stage, (void)fraction;
    log->calls++;
    log->swapped += log->ctx->progress != count_progress || log->ctx->progress_user != log;
    return 0;
}

static void log_ignore(void *user, int level, const char *text)
{
    (void)user, (void)level, (void)text;
}

/* Two unit boxes 16 apart in a cube outline of side L, centred on them. The cell box is
 * then 2 (L/2 + 0.1 × 16) × 1.0000000372529 wide (cells.c: the outline plus a tenth of
 * the components' distance, times an irrational-looking margin), and L is chosen to make
 * that 131070 × 2^-10. Every tet meets the outline grown by 1% of its diagonal, so the
 * materials span the whole cell box, the box the clip snaps on: with 2^17 steps the old
 * pipeline chose 2^-10 for it, a step the Boolean refused (131070 > 2^17 − 4 steps). */
static void wide_scene(svam_ctx *ctx, svam_mesh *a, svam_mesh *b, svam_mesh *outline,
                       svam_options *o)
{
    double side = 131070.0 / 1024.0 / 1.0000000372529 - 2 * 0.1 * 16.0;
    double size_o[3];
    size_o[0] = size_o[1] = size_o[2] = side;
    unit_box(ctx, -8, 1, a);
    unit_box(ctx, 8, 1, b);
    CHECK_STATUS(svam_shape_box(ctx, size_o, NULL, outline), SVAM_OK);
    svam_options_init(o);
    o->layers = 2;
    o->spacing = 1.0;
    o->tolerance = 0;
    o->mesh_size = 16.0;
    o->quality = 0;
    o->check_outputs = 0;
}

TEST(contract_generate_leaves_the_callers_context_and_accepts_its_own_grid_step)
{
    svam_ctx ctx, before;
    svam_mesh a, b, outline;
    svam_input in[2];
    svam_options o;
    svam_result r;
    progress_log log;
    svam_status st;
    double ext;
    svam_ctx_init(&ctx);
    memset(&log, 0, sizeof log);
    log.ctx = &ctx;
    wide_scene(&ctx, &a, &b, &outline, &o);
    ctx.progress = count_progress, ctx.progress_user = &log;
    ctx.log = log_ignore, ctx.log_user = &log;
    o.max_seconds = 3600; /* routes progress through the deadline check */
    strcpy(ctx.message, "the caller's own text");
    before = ctx;
    in[0].mesh = &a, in[0].name = "a";
    in[1].mesh = &b, in[1].name = "b";
    st = svam_generate(&ctx, in, 2, &outline, &o, &r);
    CHECK_MSG(st == SVAM_OK, "%s: %s", svam_status_name(st), ctx.message);
    CHECK(memcmp(&ctx, &before, sizeof ctx) == 0);
    CHECK(ctx.progress == count_progress && ctx.progress_user == &log);
    CHECK(strcmp(ctx.message, "the caller's own text") == 0);
    CHECK(log.calls > 0);
    CHECK_MSG(log.swapped == 0, "%d of %d progress calls found the caller's callback replaced",
              log.swapped, log.calls);
    if (st == SVAM_OK) {
        /* the tets span the cell box: its side is the extent the clip snapped on */
        double lo = HUGE_VAL, hi = -HUGE_VAL;
        size_t i;
        for (i = 0; i < r.tets.nv; i++) {
            lo = r.tets.V[3 * i] < lo ? r.tets.V[3 * i] : lo;
            hi = r.tets.V[3 * i] > hi ? r.tets.V[3 * i] : hi;
        }
        ext = hi - lo;
        CHECK_MSG(ext > 131068.0 / 1024 && ext <= 131072.0 / 1024, "box side %.9g", ext);
        CHECK(r.material[0].nt > 0 && r.material[1].nt > 0);
    }
    svam_result_free(&ctx, &r);
    /* a failure writes the message, and still leaves the callbacks alone */
    o.layers = 0;
    CHECK_STATUS(svam_generate(&ctx, in, 2, &outline, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(ctx.progress == count_progress && ctx.progress_user == &log && ctx.log == log_ignore);
    CHECK(strstr(ctx.message, "layers") != NULL);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    svam_mesh_free(&ctx, &outline);
}

TEST(csg_grid_step_is_one_the_boolean_accepts_at_the_span_limit)
{
    double ext = 131070.0 / 1024.0, step = svam_csg_grid_step(ext);
    svam_ctx ctx;
    svam_mesh a, b;
    svam_csg_options co;
    svam_csg_result r;
    double size[3] = {1, 1, 1};
    svam_placement p;
    svam_ctx_init(&ctx);
    CHECK(step == 1.0 / 512); /* 2^-10 would give 131070 > SVAM_CSG_GRID_SPAN steps */
    CHECK(ext / step <= SVAM_CSG_GRID_SPAN && ext / (step / 2) > SVAM_CSG_GRID_SPAN);
    CHECK(svam_csg_grid_step(SVAM_CSG_GRID_SPAN / 1024.0) == 1.0 / 1024);
    CHECK(svam_csg_grid_step(0) == 0 && svam_csg_grid_step(-1) == 0 &&
          svam_csg_grid_step(HUGE_VAL) == 0 && svam_csg_grid_step(NAN) == 0);
    /* two boxes whose combined box is ext wide: the step is accepted, half of it not */
    memset(&p, 0, sizeof p);
    CHECK_STATUS(svam_shape_box(&ctx, size, &p, &a), SVAM_OK);
    p.translate[0] = ext - 1;
    CHECK_STATUS(svam_shape_box(&ctx, size, &p, &b), SVAM_OK);
    svam_csg_options_init(&co);
    co.grid_step = step;
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_UNION, &co, &r), SVAM_OK);
    CHECK(r.grid_step_used == step);
    svam_csg_result_free(&ctx, &r);
    co.grid_step = step / 2;
    CHECK_STATUS(svam_csg_boolean(&ctx, &a, &b, SVAM_CSG_UNION, &co, &r), SVAM_E_LIMIT);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
}

static const test_case cases[] = {
    T(contract_partly_filled_allocator_is_refused_by_every_call),
    T(contract_context_struct_size_is_checked),
    T(contract_every_options_struct_follows_the_one_struct_size_rule),
    T(contract_generate_leaves_the_callers_context_and_accepts_its_own_grid_step),
    T(csg_grid_step_is_one_the_boolean_accepts_at_the_span_limit),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
