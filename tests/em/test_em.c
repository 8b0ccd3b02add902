/* tests/em/test_em.c — the em module against analytic results: exact slab supermodes
 * (closed-form TM dispersion of one slab, the coupler's reference lengths), tabulated
 * Bessel values, the 2D Green's function of isotropic and anisotropic media, the
 * reciprocity of the discrete operator, and the FDFD coupler against the exact coupling
 * lengths; bad input and allocation failures.
 * Based on: Abramowitz & Stegun tables 9.1; the TM slab eigenvalue equation
 * k tan(k w/2)/ε_core = κ/ε_clad; G = (−i/4) H0^(2)(k0 |T^{-1/2} r|)/√det T. */
#include "harness.h"
#include "svam/em.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846

/* ---- exact supermodes -------------------------------------------------------------- */

/* One symmetric slab (half width a, ε_c) in a uniaxial cladding: the stack's even mode
 * must satisfy k tan(k a)/ε_c = κ/εy with κ² = (εy/εx)(β² − k0² εx). */
TEST(stack_even_mode_satisfies_the_closed_form_slab_relation)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_em_slab core = {0.2, 9.0, 9.0};
    svam_em_stack st;
    double ex[3] = {1, 2.25, 3.0}, ey[3] = {1, 2.25, 5.0};
    int k;
    test_ctx_init(&ctx, &ta);
    for (k = 0; k < 3; k++) {
        double ne, no, k0 = 2 * PI, kk, kap, lhs, rhs;
        memset(&st, 0, sizeof st);
        st.inner = &core;
        st.n_inner = 1;
        st.outer_eps_x = ex[k];
        st.outer_eps_y = ey[k];
        CHECK_STATUS(svam_em_stack_supermodes(&ctx, &st, 1.0, &ne, &no), SVAM_OK);
        CHECK(ne > no && no > sqrt(ex[k]) && ne < 3.0);
        kk = k0 * sqrt(9.0 - ne * ne);
        kap = sqrt(ey[k] / ex[k] * (k0 * k0 * ne * ne - k0 * k0 * ex[k]));
        lhs = kk * tan(kk * core.thickness) / 9.0;
        rhs = kap / ey[k];
        CHECK_NEAR(lhs, rhs, 1e-9 * rhs);
        /* odd: −k cot(k a)/ε_c = κ/εy */
        kk = k0 * sqrt(9.0 - no * no);
        kap = sqrt(ey[k] / ex[k] * (k0 * k0 * no * no - k0 * k0 * ex[k]));
        CHECK_NEAR(-kk / tan(kk * core.thickness) / 9.0, kap / ey[k], 1e-9 * kap / ey[k]);
    }
    CHECK_NO_LEAKS(&ta);
}

/* The coupler's exact lengths as quoted to one decimal (core ε 10, width 0.15 λ0, gap
 * 0.3 λ0; layers ε1 10 / ε2 2.5, f 0.5): the layered result approaches the homogenized
 * NUM as the period shrinks and exceeds it. */
TEST(coupler_exact_lengths_match_the_reference_figures)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_em_coupler c;
    const double eps[4] = {1, 2.5, 4, 6.25}, iso[4] = {4.7, 7.5, 8.6, 8.5};
    const double per[5] = {10, 20, 40, 80, 160}, lay[5] = {16.8, 27.6, 24.5, 22.6, 21.6};
    double L, num, prev = 1e9;
    int k;
    test_ctx_init(&ctx, &ta);
    for (k = 0; k < 4; k++) {
        svam_em_coupler_init(&c, eps[k]);
        CHECK_STATUS(svam_em_coupler_exact(&ctx, &c, &L, NULL, NULL), SVAM_OK);
        CHECK_MSG(fabs(L - iso[k]) <= 0.05, "eps %g: L %.4f, reference %.1f", eps[k], L, iso[k]);
    }
    svam_em_coupler_init(&c, 1);
    c.eps_x = 4; /* ε_e of 10 / 2.5 at f 0.5 */
    c.eps_y = 6.25; /* ε_o */
    CHECK_STATUS(svam_em_coupler_exact(&ctx, &c, &num, NULL, NULL), SVAM_OK);
    CHECK_MSG(fabs(num - 20.6) <= 0.05, "NUM: L %.4f", num);
    for (k = 0; k < 5; k++) {
        svam_em_coupler_init(&c, 1);
        c.cladding = SVAM_EM_LAYERS;
        c.period = 1.0 / per[k];
        CHECK_STATUS(svam_em_coupler_exact(&ctx, &c, &L, NULL, NULL), SVAM_OK);
        CHECK_MSG(fabs(L - lay[k]) <= 0.05, "period 1/%g: L %.4f, reference %.1f", per[k], L,
                  lay[k]);
        if (k >= 1) {
            CHECK(L < prev && L > num);
            prev = L;
        }
    }
    CHECK_NO_LEAKS(&ta);
}

TEST(hankel_matches_tabulated_bessel_values)
{
    /* J0, Y0 at 1, 5, 10, 30 (A&S table 9.1 and its extensions) */
    const double x[4] = {1, 5, 10, 30};
    const double j0[4] = {0.7651976865579666, -0.1775967713143383, -0.2459357644513483,
                          -0.0863679835810403};
    const double y0[4] = {0.0882569642156769, -0.3085176252490338, 0.0556711672835994,
                          -0.1172957316866640};
    double h[2];
    int k;
    for (k = 0; k < 4; k++) {
        svam_em_hankel2_0(x[k], h);
        CHECK_NEAR(h[0], j0[k], 1e-12);
        CHECK_NEAR(h[1], -y0[k], 1e-12);
    }
    /* either side of the switch from the series to the asymptotic expansion (values
     * from the series summed in 80-digit decimal arithmetic) */
    svam_em_hankel2_0(19.5, h);
    CHECK_NEAR(h[0], 0.17885382704017289, 1e-12);
    CHECK_NEAR(h[1], 0.025451742976154466, 1e-12);
    svam_em_hankel2_0(20.5, h);
    CHECK_NEAR(h[0], 0.11509696025367476, 1e-12);
    CHECK_NEAR(h[1], -0.13340956665759049, 1e-12);
}

/* ---- the 2D solver ------------------------------------------------------------------ */

typedef struct box {
    size_t n, npml;
    double *edges, *eps, *src, *field;
} box;

/* Square grid of n cells of size h centred on 0 with npml absorbing cells a side,
 * homogeneous tensor (exx, eyy, exy), unit source at the centre cell (n odd). */
static int box_solve(box *b, size_t n, double h, size_t npml, double exx, double eyy,
                     double exy)
{
    svam_ctx ctx;
    svam_em_grid g;
    svam_em_stats st;
    size_t i, c = (n / 2) * n + n / 2;
    int ok;
    b->n = n;
    b->npml = npml;
    b->edges = (double *)malloc((n + 1) * sizeof(double));
    b->eps = (double *)malloc(3 * n * n * sizeof(double));
    b->src = (double *)calloc(2 * n * n, sizeof(double));
    b->field = (double *)malloc(2 * n * n * sizeof(double));
    for (i = 0; i <= n; i++)
        b->edges[i] = ((double)i - n / 2.0) * h;
    for (i = 0; i < n * n; i++) {
        b->eps[3 * i] = exx;
        b->eps[3 * i + 1] = eyy;
        b->eps[3 * i + 2] = exy;
    }
    b->src[2 * c] = 1;
    memset(&g, 0, sizeof g);
    g.nx = g.ny = n;
    g.x_edges = g.y_edges = b->edges;
    g.eps = b->eps;
    g.pml_cells[0] = g.pml_cells[1] = g.pml_cells[2] = g.pml_cells[3] = npml;
    g.wavelength = 1;
    svam_ctx_init(&ctx);
    ok = svam_em_solve(&ctx, &g, b->src, b->field, &st) == SVAM_OK;
    CHECK_MSG(ok, "%s", ctx.message);
    CHECK(st.residual <= 1e-9);
    return ok;
}

static void box_free(box *b)
{
    free(b->edges);
    free(b->eps);
    free(b->src);
    free(b->field);
}

/* Largest relative error of the field against G over cells at distance 0.3..0.7 λ0 in
 * eight directions. T = ε/det ε; G = (−i/4) H0^(2)(k0 √(rᵀT⁻¹r)) / √det T. */
static double green_error(const box *b, double h, double exx, double eyy, double exy)
{
    double det = exx * eyy - exy * exy, txx = exx / det, tyy = eyy / det, txy = exy / det;
    double dett = txx * tyy - txy * txy, worst = 0;
    long n = (long)b->n, m = n / 2, di, dj;
    for (dj = -m; dj <= m; dj++) {
        for (di = -m; di <= m; di++) {
            double x = di * h, y = dj * h, r = sqrt(x * x + y * y), u2, hk[2], gr, gi, er;
            size_t c = (size_t)((dj + m) * n + (di + m));
            if (r < 0.3 || r > 0.7 || (di != 0 && dj != 0 && labs(di) != labs(dj)))
                continue;
            u2 = (tyy * x * x - 2 * txy * x * y + txx * y * y) / dett; /* rᵀ T⁻¹ r */
            svam_em_hankel2_0(2 * PI * sqrt(u2), hk);
            gr = hk[1] / 4 / sqrt(dett);  /* (−i/4)(J0 − iY0) = −Y0/4 − iJ0/4 */
            gi = -hk[0] / 4 / sqrt(dett);
            er = hypot(b->field[2 * c] - gr, b->field[2 * c + 1] - gi) / hypot(gr, gi);
            if (er > worst)
                worst = er;
        }
    }
    return worst;
}

/* A point source in a homogeneous isotropic medium (ε 2, about 28 cells per wavelength
 * in the medium at the finer grid) against ε (−i/4) H0^(2)(k r); second order: halving
 * the step divides the error by about four. */
TEST(point_source_matches_the_2d_greens_function)
{
    box a, b;
    double ea = 1, eb = 1;
    if (box_solve(&a, 81, 1.0 / 20, 10, 2, 2, 0))
        ea = green_error(&a, 1.0 / 20, 2, 2, 0);
    if (box_solve(&b, 161, 1.0 / 40, 20, 2, 2, 0))
        eb = green_error(&b, 1.0 / 40, 2, 2, 0);
    printf("green's function: worst relative error %.4f at h = 1/20, %.4f at 1/40 (ratio %.2f)\n",
           ea, eb, ea / eb);
    CHECK(eb < 0.015);
    CHECK(ea / eb > 3 && ea / eb < 5.5);
    box_free(&a);
    box_free(&b);
}

/* A rotated anisotropic medium (εxy ≠ 0) exercises the corner stencil. */
TEST(anisotropic_point_source_matches_the_stretched_greens_function)
{
    box b;
    double e = 1;
    if (box_solve(&b, 161, 1.0 / 40, 20, 3.0, 2.0, 0.8))
        e = green_error(&b, 1.0 / 40, 3.0, 2.0, 0.8);
    printf("anisotropic green's function: worst relative error %.4f at h = 1/40\n", e);
    CHECK(e < 0.02);
    box_free(&b);
}

/* The discrete operator is complex symmetric: field at q from a source at p equals the
 * field at p from the source at q, with PEC cells, εxy, absorbers, non-uniform cells. */
TEST(solver_is_reciprocal_on_an_irregular_grid)
{
    enum { NX = 23, NY = 31 };
    double xe[NX + 1], ye[NY + 1], eps[3 * NX * NY], s1[2 * NX * NY], s2[2 * NX * NY];
    double f1[2 * NX * NY], f2[2 * NX * NY];
    uint8_t pec[NX * NY];
    size_t i, p = 5 * NX + 4, q = 24 * NX + 17;
    unsigned seed = 12345;
    svam_ctx ctx;
    test_alloc ta;
    svam_em_grid g;
    for (i = 0; i <= NX; i++)
        xe[i] = 0.05 * i + 0.004 * sin(3.0 * i);
    for (i = 0; i <= NY; i++)
        ye[i] = 0.04 * i + 0.003 * cos(2.0 * i);
    for (i = 0; i < NX * NY; i++) {
        double a, bb, th;
        seed = seed * 1103515245u + 12345u;
        a = 1 + (seed >> 16) % 900 / 100.0;
        seed = seed * 1103515245u + 12345u;
        bb = 1 + (seed >> 16) % 900 / 100.0;
        th = (double)(i % 7);
        eps[3 * i] = a * cos(th) * cos(th) + bb * sin(th) * sin(th);
        eps[3 * i + 1] = a * sin(th) * sin(th) + bb * cos(th) * cos(th);
        eps[3 * i + 2] = (a - bb) * sin(th) * cos(th);
        pec[i] = (i % NX > 9 && i % NX < 13 && i / NX > 12 && i / NX < 18);
    }
    memset(s1, 0, sizeof s1);
    memset(s2, 0, sizeof s2);
    s1[2 * p] = 1;
    s2[2 * q] = 1;
    memset(&g, 0, sizeof g);
    g.nx = NX;
    g.ny = NY;
    g.x_edges = xe;
    g.y_edges = ye;
    g.eps = eps;
    g.pec = pec;
    g.pml_cells[0] = 3;
    g.pml_cells[1] = 4;
    g.pml_cells[2] = 5;
    g.pml_cells[3] = 2;
    g.wavelength = 0.7;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_em_solve(&ctx, &g, s1, f1, NULL), SVAM_OK);
    CHECK_STATUS(svam_em_solve(&ctx, &g, s2, f2, NULL), SVAM_OK);
    CHECK(hypot(f1[2 * q], f1[2 * q + 1]) > 1e-6);
    CHECK_NEAR(f1[2 * q], f2[2 * p], 1e-9 * hypot(f1[2 * q], f1[2 * q + 1]));
    CHECK_NEAR(f1[2 * q + 1], f2[2 * p + 1], 1e-9 * hypot(f1[2 * q], f1[2 * q + 1]));
    /* PEC cells carry no field */
    CHECK(f1[2 * (15 * NX + 11)] == 0 && f1[2 * (15 * NX + 11) + 1] == 0);
    CHECK_NO_LEAKS(&ta);
}

TEST(solver_refuses_bad_grids_with_a_message)
{
    double xe[4] = {0, 1, 2, 3}, bad[4] = {0, 1, 1, 3}, eps[27], src[18] = {0}, f[18];
    svam_ctx ctx;
    svam_em_grid g;
    size_t i;
    for (i = 0; i < 9; i++) {
        eps[3 * i] = eps[3 * i + 1] = 2;
        eps[3 * i + 2] = 0;
    }
    memset(&g, 0, sizeof g);
    g.nx = g.ny = 3;
    g.x_edges = xe;
    g.y_edges = bad;
    g.eps = eps;
    g.wavelength = 1;
    svam_ctx_init(&ctx);
    CHECK_STATUS(svam_em_solve(&ctx, &g, src, f, NULL), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "y edge 2") != NULL);
    g.y_edges = xe;
    eps[3 * 4 + 2] = 3; /* εxy² > εxx εyy */
    CHECK_STATUS(svam_em_solve(&ctx, &g, src, f, NULL), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "cell 4") != NULL);
    eps[3 * 4 + 2] = 0;
    g.pml_cells[0] = 2;
    g.pml_cells[1] = 2;
    CHECK_STATUS(svam_em_solve(&ctx, &g, src, f, NULL), SVAM_E_INVALID_ARG);
    g.pml_cells[0] = g.pml_cells[1] = 0;
    g.wavelength = NAN;
    CHECK_STATUS(svam_em_solve(&ctx, &g, src, f, NULL), SVAM_E_INVALID_ARG);
}

/* ---- the coupler -------------------------------------------------------------------- */

/* The coarsest grid that keeps every case within 2% (measured: at most 1.7%). */
#define TEST_DX 0.0125
#define TEST_DY 0.0125

static void fdfd_against_exact(const svam_em_coupler *c, const char *name)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_em_coupler_options o;
    svam_em_coupler_result r;
    double exact;
    test_ctx_init(&ctx, &ta);
    svam_em_coupler_options_init(&o);
    o.dx = TEST_DX;
    o.dy = TEST_DY;
    CHECK_STATUS(svam_em_coupler_exact(&ctx, c, &exact, NULL, NULL), SVAM_OK);
    CHECK_STATUS(svam_em_coupler_run(&ctx, c, &o, &r), SVAM_OK);
    printf("%s: FDFD %.4f, exact %.4f (%+.2f%%), max transfer %.3f, %lux%lu cells\n", name,
           r.coupling_length, exact, 100 * (r.coupling_length / exact - 1), r.max_transfer,
           (unsigned long)r.nx, (unsigned long)r.ny);
    CHECK_MSG(fabs(r.coupling_length / exact - 1) < 0.02, "%s: %.4f vs %.4f", name,
              r.coupling_length, exact);
    CHECK(r.max_transfer > 0.9 && r.max_transfer <= 1);
    svam_em_coupler_result_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
}

static void uniform(double ex, double ey, const char *name)
{
    svam_em_coupler c;
    svam_em_coupler_init(&c, ex);
    c.eps_y = ey;
    fdfd_against_exact(&c, name);
}

static void layers(double periods_per_wavelength, const char *name)
{
    svam_em_coupler c;
    svam_em_coupler_init(&c, 1);
    c.cladding = SVAM_EM_LAYERS;
    c.period = 1.0 / periods_per_wavelength;
    fdfd_against_exact(&c, name);
}

TEST(fdfd_coupling_length_in_air_within_2_percent_of_exact) { uniform(1, 1, "air"); }
TEST(fdfd_coupling_length_in_eps_2_5_within_2_percent_of_exact) { uniform(2.5, 2.5, "eps 2.5"); }
TEST(fdfd_coupling_length_in_eps_4_within_2_percent_of_exact) { uniform(4, 4, "eps 4"); }
TEST(fdfd_coupling_length_in_eps_6_25_within_2_percent_of_exact)
{
    uniform(6.25, 6.25, "eps 6.25");
}
TEST(fdfd_coupling_length_uniaxial_4_6_25_within_2_percent_of_exact)
{
    uniform(4, 6.25, "uniaxial");
}
TEST(fdfd_coupling_length_layers_period_20_within_2_percent_of_exact) { layers(20, "layers /20"); }
TEST(fdfd_coupling_length_layers_period_40_within_2_percent_of_exact) { layers(40, "layers /40"); }
TEST(fdfd_coupling_length_layers_period_80_within_2_percent_of_exact) { layers(80, "layers /80"); }

TEST(coupler_refuses_bad_parameters_with_a_message)
{
    svam_ctx ctx;
    svam_em_coupler c;
    svam_em_coupler_result r;
    double L;
    svam_ctx_init(&ctx);
    svam_em_coupler_init(&c, 1);
    c.gap = -1;
    CHECK_STATUS(svam_em_coupler_run(&ctx, &c, NULL, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "gap") != NULL);
    CHECK(r.field_abs == NULL && r.nx == 0);
    svam_em_coupler_init(&c, 1);
    c.cladding = SVAM_EM_LAYERS;
    c.fill = 1;
    CHECK_STATUS(svam_em_coupler_exact(&ctx, &c, &L, NULL, NULL), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "fill") != NULL);
    svam_em_coupler_init(&c, NAN);
    CHECK_STATUS(svam_em_coupler_exact(&ctx, &c, &L, NULL, NULL), SVAM_E_INVALID_ARG);
}

/* Every allocation failure of a (coarse) coupler run returns SVAM_E_NOMEM, an empty
 * result and no leak; the run eventually succeeds with its field. */
TEST(coupler_every_allocation_failure_is_clean)
{
    long k;
    int done = 0;
    svam_em_coupler c;
    svam_em_coupler_options o;
    svam_em_coupler_init(&c, 2.5);
    svam_em_coupler_options_init(&o);
    o.dx = 0.025;
    o.dy = 0.025;
    o.max_length = 2; /* short of the coupling length: "inf", few rows */
    o.want_field = 1;
    for (k = 1; !done && k < 2000; k++) {
        test_alloc ta;
        svam_ctx ctx;
        svam_em_coupler_result r;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_em_coupler_run(&ctx, &c, &o, &r);
        if (st == SVAM_OK) {
            done = 1;
            CHECK(r.field_abs != NULL && r.x_edges != NULL && r.y_edges != NULL);
            CHECK(isinf(r.coupling_length) && r.max_transfer > 0.05);
            svam_em_coupler_result_free(&ctx, &r);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(r.field_abs == NULL && r.nx == 0 && r.coupling_length == 0);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(done);
}

static const test_case cases[] = {
    T(stack_even_mode_satisfies_the_closed_form_slab_relation),
    T(coupler_exact_lengths_match_the_reference_figures),
    T(hankel_matches_tabulated_bessel_values),
    T(point_source_matches_the_2d_greens_function),
    T(anisotropic_point_source_matches_the_stretched_greens_function),
    T(solver_is_reciprocal_on_an_irregular_grid),
    T(solver_refuses_bad_grids_with_a_message),
    T(fdfd_coupling_length_in_air_within_2_percent_of_exact),
    T(fdfd_coupling_length_in_eps_2_5_within_2_percent_of_exact),
    T(fdfd_coupling_length_in_eps_4_within_2_percent_of_exact),
    T(fdfd_coupling_length_in_eps_6_25_within_2_percent_of_exact),
    T(fdfd_coupling_length_uniaxial_4_6_25_within_2_percent_of_exact),
    T(fdfd_coupling_length_layers_period_20_within_2_percent_of_exact),
    T(fdfd_coupling_length_layers_period_40_within_2_percent_of_exact),
    T(fdfd_coupling_length_layers_period_80_within_2_percent_of_exact),
    T(coupler_refuses_bad_parameters_with_a_message),
    T(coupler_every_allocation_failure_is_clean),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
