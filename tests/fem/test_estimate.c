/* tests/fem/test_estimate.c — the interpolation-error estimate: exact for linear fields,
 * the recovered Hessian of a quadratic on a lattice, and level-set displacements of the
 * spherical capacitor measured against the exact potential. */
#include "harness.h"
#include "fem_meshes.h"
#include "svam/fem.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

TEST(fem_interpolation_error_of_a_linear_field_is_zero)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    double *u, *err, worst = 0;
    size_t v, t;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(6, 5, 4, 0.3, 0.2, 3u, &m) == 0);
    u = (double *)malloc(m.nv * sizeof *u);
    err = (double *)malloc(m.nt * sizeof *err);
    for (v = 0; v < m.nv; v++)
        u[v] = 0.5 + 2.0 * m.V[3 * v] - 1.25 * m.V[3 * v + 1] + 0.75 * m.V[3 * v + 2];
    CHECK_STATUS(svam_fem_interpolation_error(&ctx, &m, u, NULL, err), SVAM_OK);
    for (t = 0; t < m.nt; t++)
        worst = err[t] > worst ? err[t] : worst;
    CHECK_MSG(worst < 1e-12, "largest estimate %g for a linear field", worst);
    free(u), free(err);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

static double quadratic(const double *x) /* Hessian [[2,1,0],[1,4,0],[0,0,6]] */
{
    return x[0] * x[0] + 2 * x[1] * x[1] + 3 * x[2] * x[2] + x[0] * x[1];
}

/* Largest eigenvalue of [[2,1,0],[1,4,0],[0,0,6]]: 6 (the 2×2 block's are 3 ± √2). */
static double spectral_radius_of_test_hessian(void)
{
    return 6.0;
}

static double longest_edge2(const svam_tetmesh *m, size_t t)
{
    double best = 0;
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = i + 1; j < 4; j++) {
            double d2 = 0;
            for (k = 0; k < 3; k++) {
                double d = m->V[3 * m->T[4 * t + i] + k] - m->V[3 * m->T[4 * t + j] + k];
                d2 += d * d;
            }
            best = d2 > best ? d2 : best;
        }
    return best;
}

TEST(fem_recovered_hessian_of_a_quadratic_is_exact_inside_a_regular_lattice)
{
    const double hess_norm = spectral_radius_of_test_hessian();
    const int n = 8;
    const double h = 0.25;
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    double *u, *err, worst = 0;
    size_t v, t, interior = 0;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(n, n, n, h, 0.0, 1u, &m) == 0);
    u = (double *)malloc(m.nv * sizeof *u);
    err = (double *)malloc(m.nt * sizeof *err);
    for (v = 0; v < m.nv; v++)
        u[v] = quadratic(m.V + 3 * v);
    CHECK_STATUS(svam_fem_interpolation_error(&ctx, &m, u, NULL, err), SVAM_OK);
    for (t = 0; t < m.nt; t++) {
        int j, k, inside = 1;
        for (j = 0; j < 4; j++) /* every vertex's patch is a whole lattice star */
            for (k = 0; k < 3; k++) {
                double x = m.V[3 * m.T[4 * t + j] + k];
                inside &= x > 0.5 * h && x < (n - 0.5) * h;
            }
        if (inside) {
            double want = 0.125 * longest_edge2(&m, t) * hess_norm;
            double rel = fabs(err[t] - want) / want;
            worst = rel > worst ? rel : worst;
            interior++;
        }
    }
    CHECK(interior > 1000);
    CHECK_MSG(worst < 1e-9, "recovered Hessian off by %g (relative) in an interior tet", worst);
    free(u), free(err);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

static double capacitor_potential(double r, double r1, double r2)
{
    return (1.0 / r1 - 1.0 / r) / (1.0 / r1 - 1.0 / r2);
}

static double capacitor_radius_of_level(double c, double r1, double r2)
{
    return 1.0 / (1.0 / r1 - c * (1.0 / r1 - 1.0 / r2));
}

/* Largest measured distance between the level sets u_h = c (c = 1/8 .. 7/8, crossing
 * points on the mesh edges) and the exact spheres, and the largest estimated one,
 * err / |∇u_h|, over the tets those level sets cross. */
static void capacitor_level_errors(int n, int nr, double *measured, double *estimated)
{
    const double r1 = 0.5, r2 = 1.0;
    svam_tetmesh m;
    svam_ctx ctx;
    svam_solver_options o;
    int *layer, lev;
    uint8_t *fix;
    double *u, *err, *grad;
    size_t v, t;
    svam_ctx_init(&ctx);
    *measured = *estimated = 0;
    CHECK(fem_shell_mesh(n, nr, r1, r2, &m, &layer) == 0);
    fix = (uint8_t *)malloc(m.nv);
    u = (double *)malloc(m.nv * sizeof *u);
    err = (double *)malloc(m.nt * sizeof *err);
    grad = (double *)malloc(3 * m.nt * sizeof *grad);
    for (v = 0; v < m.nv; v++) {
        fix[v] = layer[v] == 0 || layer[v] == nr;
        u[v] = layer[v] == nr ? 1.0 : 0.0;
    }
    svam_solver_options_init(&o);
    o.rel_tol = 1e-12;
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m, fix, u, &o, NULL), SVAM_OK);
    CHECK_STATUS(svam_fem_interpolation_error(&ctx, &m, u, NULL, err), SVAM_OK);
    CHECK_STATUS(svam_fem_gradient(&ctx, &m, u, grad), SVAM_OK);
    for (t = 0; t < m.nt; t++) {
        const uint32_t *T = m.T + 4 * t;
        double g = sqrt(grad[3 * t] * grad[3 * t] + grad[3 * t + 1] * grad[3 * t + 1] +
                        grad[3 * t + 2] * grad[3 * t + 2]);
        for (lev = 1; lev < 8; lev++) {
            double c = lev / 8.0, rc = capacitor_radius_of_level(c, r1, r2);
            int i, j, k, crossed = 0;
            for (i = 0; i < 4; i++)
                for (j = i + 1; j < 4; j++) {
                    double a = u[T[i]] - c, b = u[T[j]] - c, s, x[3], r;
                    if ((a < 0) == (b < 0))
                        continue;
                    crossed = 1;
                    s = a / (a - b);
                    for (k = 0; k < 3; k++)
                        x[k] = m.V[3 * T[i] + k] + s * (m.V[3 * T[j] + k] - m.V[3 * T[i] + k]);
                    r = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
                    if (fabs(r - rc) > *measured)
                        *measured = fabs(r - rc);
                }
            if (crossed && err[t] / g > *estimated)
                *estimated = err[t] / g;
        }
    }
    CHECK(capacitor_potential(r1, r1, r2) == 0.0);
    free(fix), free(u), free(err), free(grad), free(layer);
    fem_mesh_free(&m);
}

TEST(fem_estimated_level_set_error_tracks_the_spherical_capacitor)
{
    double measured[3], estimated[3];
    int i;
    for (i = 0; i < 3; i++) {
        capacitor_level_errors(4 << i, 2 << i, &measured[i], &estimated[i]);
        printf("  capacitor n=%d: level sets off by %.4g, estimated %.4g (ratio %.2f)\n",
               4 << i, measured[i], estimated[i], estimated[i] / measured[i]);
    }
    for (i = 0; i < 3; i++)
        CHECK_MSG(estimated[i] >= measured[i] && estimated[i] <= 4 * measured[i],
                  "n=%d: estimate %g against measured %g", 4 << i, estimated[i], measured[i]);
    for (i = 0; i < 2; i++)
        CHECK_MSG(measured[i] / measured[i + 1] > 3.0 && estimated[i] / estimated[i + 1] > 3.0,
                  "halving h: measured %g -> %g, estimated %g -> %g", measured[i],
                  measured[i + 1], estimated[i], estimated[i + 1]);
}

TEST(fem_interpolation_error_allocation_failures_return_nomem_and_leak_nothing)
{
    svam_tetmesh m;
    double *u, *err;
    size_t v, k;
    CHECK(fem_grid_mesh(3, 3, 3, 1.0, 0.1, 2u, &m) == 0);
    u = (double *)malloc(m.nv * sizeof *u);
    err = (double *)malloc(m.nt * sizeof *err);
    for (v = 0; v < m.nv; v++)
        u[v] = quadratic(m.V + 3 * v);
    for (k = 1;; k++) {
        svam_ctx ctx;
        test_alloc ta;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = (long)k;
        st = svam_fem_interpolation_error(&ctx, &m, u, NULL, err);
        CHECK_NO_LEAKS(&ta);
        if (st == SVAM_OK)
            break;
        CHECK_STATUS(st, SVAM_E_NOMEM);
    }
    CHECK(k >= 3);
    free(u), free(err);
    fem_mesh_free(&m);
}

static const test_case cases[] = {
    T(fem_interpolation_error_of_a_linear_field_is_zero),
    T(fem_recovered_hessian_of_a_quadratic_is_exact_inside_a_regular_lattice),
    T(fem_estimated_level_set_error_tracks_the_spherical_capacitor),
    T(fem_interpolation_error_allocation_failures_return_nomem_and_leak_nothing),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
