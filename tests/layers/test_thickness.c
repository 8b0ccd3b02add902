/* tests/layers/test_thickness.c — the layer thickness measure against slabs of known
 * widths: a linear field on a jittered Kuhn grid, levels at chosen values, so that every
 * layer is a slab whose width (and the volume-weighted percentiles of the widths) is known
 * in closed form, independent of the tracer.
 * Based on: weighted percentiles of a step distribution; Horvitz–Thompson estimation
 * (a sample drawn with unequal probabilities, weighted by their inverses). */
#include "harness.h"
#include "layers_grid.h"
#include "svam/layers.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Levels of u = x on the unit cube: bands 0, 2, 4 (material 1) are slabs 0.05, 0.15 and
 * 0.30 wide, bands 1, 3 (material 2) 0.20 and 0.10 wide; band 5 (0.8..1) reaches the
 * cube's far face, where a line leaves the mesh, so it is no measured layer. */
static const double slab_levels[5] = {0.05, 0.25, 0.40, 0.50, 0.80};

typedef struct slab_case {
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    double *u, *weight;
} slab_case;

/* n³ grid, u = x, weight = tet volume × (4 where the centroid has x > 0.5, else 1): the
 * weights are far from uniform, and the heavy region is where the widest slab lies. */
static void slab_init(slab_case *c, int n, uint64_t seed)
{
    grid_rng rng;
    size_t i, t;
    memset(c, 0, sizeof *c);
    test_ctx_init(&c->ctx, &c->ta);
    rng.state = seed;
    CHECK(grid_mesh(&c->m, n, 0.3, &rng) == 0);
    c->u = (double *)malloc(c->m.nv * sizeof *c->u);
    c->weight = (double *)malloc(c->m.nt * sizeof *c->weight);
    for (i = 0; i < c->m.nv; i++)
        c->u[i] = c->m.V[3 * i];
    for (t = 0; t < c->m.nt; t++) {
        const double *p[4];
        double cx = 0;
        int k;
        for (k = 0; k < 4; k++)
            p[k] = c->m.V + 3 * (size_t)c->m.T[4 * t + k], cx += 0.25 * p[k][0];
        c->weight[t] = fabs(grid_orient(p[0], p[1], p[2], p[3])) / 6.0 * (cx > 0.5 ? 4.0 : 1.0);
    }
}

static void slab_done(slab_case *c)
{
    CHECK_NO_LEAKS(&c->ta);
    free(c->u);
    free(c->weight);
    grid_free(&c->m);
}

/* The exact figures: material 1's weighted volume is 0.05 + 0.15 + 4·0.30 = 1.4, in
 * which the 0.05 slab holds 3.6%, the 0.15 slab 10.7% and the 0.30 slab 85.7%: p1 =
 * 0.05, p5 = 0.15 (3.6% < 5%), p50 = p95 = 0.30. Material 2:
 * 0.20 (x in 0.05..0.25, weight 1) and 0.10 (0.40..0.50, weight 1): 2/3 and 1/3 of 0.3, so
 * p5 = 0.10, p50 = p95 = 0.20. */
static void check_slab_figures(const svam_layers_thickness th[2])
{
    CHECK_NEAR(th[0].p1, 0.05, 0.02);
    CHECK_NEAR(th[0].p5, 0.15, 0.02);
    CHECK_NEAR(th[0].p50, 0.30, 0.02);
    CHECK_NEAR(th[0].p95, 0.30, 0.02);
    CHECK_NEAR(th[0].volume, 1.4, 0.03);
    CHECK_NEAR(th[0].mean, (0.05 * 0.05 + 0.15 * 0.15 + 1.2 * 0.30) / 1.4, 0.03);
    CHECK_NEAR(th[1].p5, 0.10, 0.02);
    CHECK_NEAR(th[1].p50, 0.20, 0.02);
    CHECK_NEAR(th[1].p95, 0.20, 0.02);
    CHECK_NEAR(th[1].volume, 0.3, 0.03);
}

TEST(thickness_of_slabs_is_their_width_by_weighted_volume_when_every_tet_is_traced)
{
    slab_case c;
    svam_layers_thickness th[2];
    size_t dropped = 0;
    slab_init(&c, 12, 7); /* 10368 tets: all traced */
    CHECK_STATUS(svam_layers_measure_thickness(&c.ctx, &c.m, c.u, slab_levels, 5, c.weight,
                                               NULL, NULL, NULL, 0, th, &dropped),
                 SVAM_OK);
    check_slab_figures(th);
    /* every tet below x = 0.8 gives at least one sample (a tet in two bands gives two) */
    CHECK(th[0].samples + th[1].samples >= (size_t)(0.75 * (double)c.m.nt));
    slab_done(&c);
}

TEST(thickness_of_slabs_is_their_width_by_weighted_volume_when_the_tets_are_sampled)
{
    slab_case c;
    svam_layers_thickness th[2], again[2];
    size_t dropped = 0;
    slab_init(&c, 22, 11); /* 63888 tets: about 16384 traced, drawn by weight */
    CHECK_STATUS(svam_layers_measure_thickness(&c.ctx, &c.m, c.u, slab_levels, 5, c.weight,
                                               NULL, NULL, NULL, 0, th, &dropped),
                 SVAM_OK);
    check_slab_figures(th);
    CHECK(th[0].samples + th[1].samples < c.m.nt / 3);
    CHECK(th[0].samples + th[1].samples > 8000);
    /* the draw is a hash of the tet: the same figures every time */
    CHECK_STATUS(svam_layers_measure_thickness(&c.ctx, &c.m, c.u, slab_levels, 5, c.weight,
                                               NULL, NULL, NULL, 0, again, NULL),
                 SVAM_OK);
    CHECK(memcmp(th, again, sizeof th) == 0);
    slab_done(&c);
}

static const test_case cases[] = {
    T(thickness_of_slabs_is_their_width_by_weighted_volume_when_every_tet_is_traced),
    T(thickness_of_slabs_is_their_width_by_weighted_volume_when_the_tets_are_sampled),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
