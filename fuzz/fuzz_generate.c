/* fuzz/fuzz_generate.c — libFuzzer target for svam_generate on small scenes. The bytes
 * choose 1..3 components (boxes, cylinders, spheres from the shape functions with fuzzed
 * sizes, rotations and positions, or a tiny raw triangle mesh taken from the bytes), an
 * optional box outline and the options (layers 0..20, fill, permittivities, box scale,
 * spacing), with coarse sampling and tets and max_seconds as a hard bound so that one run stays well
 * under a second. Every run must end in a status: any error is fine if it says why and
 * leaves the result empty; on success the materials must be closed, oriented, finite
 * meshes with finite volumes. A counting allocator proves nothing leaks.
 * Based on: libFuzzer's LLVMFuzzerTestOneInput contract. */
#include "fuzz_bytes.h"
#include "svam/svam.h"
#include <math.h>
#include <stdio.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void take_placement(bytes *b, svam_placement *p)
{
    int k;
    for (k = 0; k < 3; k++)
        p->rotate_deg[k] = take(b) & 1 ? take_range(b, 0, 360) : 0;
    for (k = 0; k < 3; k++)
        p->translate[k] = take_range(b, -6, 6);
}

/* Up to 8 vertices and 12 triangles straight from the bytes: mostly not a solid, which is
 * what the validation has to say. */
static svam_status take_raw_mesh(svam_ctx *ctx, bytes *b, svam_mesh *m)
{
    size_t i;
    m->nv = 4 + take(b) % 5;
    m->nt = 4 + take(b) % 9;
    m->V = (double *)ctx->allocator.malloc_fn(ctx->allocator.user, m->nv * 3 * sizeof(double));
    m->T = (uint32_t *)ctx->allocator.malloc_fn(ctx->allocator.user, m->nt * 3 * sizeof(uint32_t));
    if (!m->V || !m->T) {
        svam_mesh_free(ctx, m);
        return SVAM_E_NOMEM;
    }
    for (i = 0; i < 3 * m->nv; i++)
        m->V[i] = take_range(b, -4, 4);
    for (i = 0; i < 3 * m->nt; i++)
        m->T[i] = take(b) % (uint32_t)m->nv;
    return SVAM_OK;
}

static svam_status take_component(svam_ctx *ctx, bytes *b, svam_mesh *m)
{
    svam_placement p;
    double size[3];
    unsigned kind = take(b) % 4;
    int k;
    memset(&p, 0, sizeof p);
    memset(m, 0, sizeof *m);
    if (kind == 3)
        return take_raw_mesh(ctx, b, m);
    for (k = 0; k < 3; k++)
        size[k] = take_range(b, 0.05, 5);
    take_placement(b, &p);
    if (kind == 0)
        return svam_shape_box(ctx, size, &p, m);
    if (kind == 1)
        return svam_shape_cylinder(ctx, 0.5 * size[0], size[1], 3 + (int)(take(b) % 14), &p, m);
    return svam_shape_sphere(ctx, 0.5 * size[0], 2 + (int)(take(b) % 6), 3 + (int)(take(b) % 8),
                             &p, m);
}

static void take_options(bytes *b, svam_options *o)
{
    unsigned flags = take(b);
    svam_options_init(o);
    o->tolerance = 0; /* one mesh per input: fuzzing wants many runs */
    o->layers = (int)(take(b) % 21); /* 0 is refused: an error path too */
    o->fill = take_range(b, 0, 1);
    o->eps1 = take_range(b, 0, 20);
    o->eps2 = take_range(b, 0, 20);
    o->box_scale = take_range(b, 1, 10);
    /* Coarse: automatic spacing (0) refines until the cells are clean, seconds under ASan */
    o->spacing = take_range(b, 0.8, 4);
    o->mesh_size = take_range(b, 3, 10); /* coarse tets: a few thousand at most */
    o->quality = flags & 2 ? 0 : 2.0;
    o->fill_by_volume = (flags & 4) == 0;
    o->float_output = (flags & 8) != 0;
    o->check_outputs = (flags & 16) == 0;
    o->max_tets = 200000;
    o->max_seconds = 2;   /* the hard bound; libFuzzer's -timeout is far above it */
    o->max_memory_mb = 512;
}

/* A material solid: indices in range, finite coordinates and volume, and (topology only)
 * closed and consistently oriented. */
static void check_material(svam_ctx *ctx, const svam_mesh *m)
{
    svam_diagnose_options d;
    svam_mesh_report r;
    size_t i;
    for (i = 0; i < 3 * m->nt; i++)
        fuzz_require(m->T[i] < m->nv);
    for (i = 0; i < 3 * m->nv; i++)
        fuzz_require(isfinite(m->V[i]));
    fuzz_require(isfinite(svam_mesh_volume(m)));
    if (m->nt == 0)
        return;
    svam_diagnose_options_init(&d);
    d.skip_self_intersections = 1;
    fuzz_require(svam_mesh_diagnose(ctx, m, &d, &r) == SVAM_OK);
    fuzz_require(r.boundary_edges == 0 && r.nonmanifold_edges == 0 && r.misoriented_edges == 0);
}

static void check_result(svam_ctx *ctx, const svam_result *res)
{
    const svam_report *rep = &res->report;
    int k;
    for (k = 0; k < 2; k++) {
        check_material(ctx, &res->material[k]);
        fuzz_require(isfinite(rep->volume[k]));
    }
    fuzz_require(isfinite(rep->volume_error) && isfinite(rep->fill_measured));
    fuzz_require(rep->fill_measured >= 0 && rep->fill_measured <= 1);
    fuzz_require(res->tets.nt > 0 && res->u != NULL && res->tet_cell != NULL);
}

static void check_failure(const svam_ctx *ctx, svam_status st, const svam_result *res)
{
    fuzz_require(st > SVAM_OK && st <= SVAM_E_INTERNAL);
    fuzz_require(ctx->message[0] != '\0');
    fuzz_require(res->material[0].nt == 0 && res->material[1].nt == 0 && res->tets.nt == 0);
    fuzz_require(res->u == NULL && res->tet_cell == NULL);
    /* SVAM_FUZZ_TRAP_INTERNAL=1: treat "an invariant check failed" as a finding too
     * (the seed internal_csg_not_closed_thin_plate_and_rod still is one) */
    if (st == SVAM_E_INTERNAL && getenv("SVAM_FUZZ_TRAP_INTERNAL"))
        __builtin_trap();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    svam_ctx ctx;
    counter live = {0};
    bytes b;
    svam_mesh parts[3], outline;
    svam_input in[3];
    svam_options o;
    svam_result res;
    svam_status st = SVAM_OK;
    size_t n, i, made = 0;
    int has_outline;
    b.p = data, b.n = size, b.at = 0;
    fuzz_ctx_init(&ctx, &live);
    memset(&outline, 0, sizeof outline);
    take_options(&b, &o);
    n = 1 + take(&b) % 3;
    for (i = 0; i < n && !st; i++) {
        st = take_component(&ctx, &b, &parts[i]);
        if (!st) {
            in[i].mesh = &parts[i], in[i].name = "fuzz";
            made++;
        }
    }
    has_outline = (take(&b) & 3) != 0;
    if (!st && has_outline) {
        double osize[3];
        svam_placement p;
        int k;
        memset(&p, 0, sizeof p);
        for (k = 0; k < 3; k++)
            osize[k] = take_range(&b, 1, 24);
        if (take(&b) & 1)
            take_placement(&b, &p);
        st = svam_shape_box(&ctx, osize, &p, &outline);
    }
    if (!st) {
        st = svam_generate(&ctx, in, n, has_outline ? &outline : NULL, &o, &res);
        if (getenv("SVAM_FUZZ_VERBOSE")) /* what a run did, for tuning the seeds */
            fprintf(stderr, "%s %s | sites %lu tets %lu tris %lu+%lu | cells %.3f tetgen %.3f "
                    "fem %.3f layers %.3f clip %.3f check %.3f total %.3f\n",
                    svam_status_name(st), ctx.message, (unsigned long)res.report.sites,
                    (unsigned long)res.report.tets, (unsigned long)res.report.output_triangles[0],
                    (unsigned long)res.report.output_triangles[1], res.report.t_cells,
                    res.report.t_tetgen, res.report.t_fem, res.report.t_layers,
                    res.report.t_clip, res.report.t_check, res.report.t_total);
        if (st == SVAM_OK)
            check_result(&ctx, &res);
        else
            check_failure(&ctx, st, &res);
        svam_result_free(&ctx, &res);
    }
    for (i = 0; i < made; i++)
        svam_mesh_free(&ctx, &parts[i]);
    svam_mesh_free(&ctx, &outline);
    fuzz_require(live.live == 0);
    return 0;
}
