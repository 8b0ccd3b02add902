/* tests/svam/test_clearance.c — layer solids and the clip's snapping grid: with the
 * level clearance the pipeline uses, sheets of one level that pass a saddle vertex on
 * either side stay apart when the Boolean snaps them.
 * Based on: include/svam/layers.h (level_clearance) and include/svam/csg.h (grid_step). */
#include "harness.h"
#include "layers/layers_grid.h"
#include "svam/svam.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Values on the levels 1/3 and 2/3 of N = 3 layers at two thirds of the vertices, off by
 * at most 1e-12: level crossings within ~1e-11 of those vertices, and saddles where a
 * vertex's neighbours lie on both sides. */
static void near_level_field(const svam_tetmesh *m, grid_rng *rng, double *u)
{
    size_t i;
    for (i = 0; i < m->nv; i++) {
        double x = grid_rnd(rng);
        u[i] = x < 0.33 ? 1.0 / 3.0 : x < 0.66 ? grid_rnd(rng) : 2.0 / 3.0;
        if (x < 0.33 || x >= 0.66)
            u[i] += 1e-12 * (grid_rnd(rng) - 0.5);
    }
}

/* Material k of the layers (inside the unit cube), intersected with a box around the
 * cube on a grid of the given step, so that only the snapping of the layers decides:
 * 1 when the Boolean succeeds and gives a valid solid, 0 otherwise. (A box face cutting
 * the layers could also meet a sheet that snaps onto it: another matter.) */
static int clip_is_solid(svam_ctx *ctx, const svam_layers_result *r, int k, double step)
{
    const double size[3] = {1.1, 1.1, 1.1};
    svam_placement pl;
    svam_mesh box;
    svam_csg_options co;
    svam_csg_result cr;
    svam_diagnose_options dopt;
    svam_mesh_report rep;
    int solid = 0;
    memset(&pl, 0, sizeof pl);
    pl.translate[0] = pl.translate[1] = pl.translate[2] = 0.5;
    CHECK_STATUS(svam_shape_box(ctx, size, &pl, &box), SVAM_OK);
    svam_csg_options_init(&co);
    co.grid_step = step;
    if (svam_csg_boolean(ctx, &r->material[k], &box, SVAM_CSG_INTERSECTION, &co, &cr) ==
        SVAM_OK) {
        svam_diagnose_options_init(&dopt);
        CHECK_STATUS(svam_mesh_diagnose(ctx, &cr.mesh, &dopt, &rep), SVAM_OK);
        solid = svam_mesh_report_is_solid(&rep);
        svam_csg_result_free(ctx, &cr);
    }
    svam_mesh_free(ctx, &box);
    return solid;
}

TEST(clip_of_layers_with_clearance_stays_solid_near_saddle_vertices)
{
    const double step = 1.0 / 1024; /* the clip's grid */
    int seed, failed_without = 0;
    for (seed = 0; seed < 6; seed++) { /* seed 5 once made the clip return a crossing */
        svam_ctx ctx;
        test_alloc ta;
        svam_tetmesh m;
        grid_rng rng;
        double *u;
        svam_layers_options o;
        svam_layers_result r;
        int k, pass;
        test_ctx_init(&ctx, &ta);
        rng.state = 500 + (uint64_t)seed;
        CHECK(grid_mesh(&m, 5, 0.2, &rng) == 0);
        u = (double *)malloc(m.nv * sizeof *u);
        near_level_field(&m, &rng, u);
        for (pass = 0; pass < 2; pass++) {
            svam_layers_options_init(&o);
            o.layers = 3;
            o.level_clearance = pass ? 8 * step : 0; /* what the pipeline asks for */
            CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
            for (k = 0; k < 2; k++) {
                int solid = clip_is_solid(&ctx, &r, k, step);
                if (pass)
                    CHECK_MSG(solid, "seed %d, material %d: clip not a valid solid", seed,
                              k + 1);
                else
                    failed_without += !solid;
            }
            svam_layers_result_free(&ctx, &r);
        }
        free(u);
        grid_free(&m);
        CHECK_NO_LEAKS(&ta);
    }
    /* the scene is hard enough: without the clearance some results are not solids (the
       layer solids themselves already self-intersect where crossings lie ~1e-11 from a
       vertex) */
    CHECK_MSG(failed_without > 0, "every clip was solid without the clearance too");
}

static const test_case cases[] = {
    T(clip_of_layers_with_clearance_stays_solid_near_saddle_vertices),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
