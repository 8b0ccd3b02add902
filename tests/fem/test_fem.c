/* tests/fem/test_fem.c — P1 stiffness invariants, patch test, spherical capacitor
 * convergence, preconditioner agreement and fallbacks, cancellation, allocation failure,
 * determinism. */
#include "harness.h"
#include "fem_meshes.h"
#include "fem/internal.h"
#include "svam/fem.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- helpers ----------------------------------------------------------------------- */

static const double lin_a = 0.25, lin_b[3] = {1.5, -0.75, 2.0};

static double linear_field(const double *x)
{
    return lin_a + lin_b[0] * x[0] + lin_b[1] * x[1] + lin_b[2] * x[2];
}

/* Dirichlet on the outer faces of a grid of side `side` (coordinates 0 or side). */
static void grid_boundary(const svam_tetmesh *m, double side, uint8_t *fix)
{
    size_t v;
    for (v = 0; v < m->nv; v++) {
        const double *x = m->V + 3 * v;
        fix[v] = x[0] <= 0.0 || x[1] <= 0.0 || x[2] <= 0.0 || x[0] >= side ||
                 x[1] >= side || x[2] >= side;
    }
}

/* The SVAM-like problem: u = 0 on a ball of nodes, u = 1 on the outer faces. */
static void svam_like_bc(const svam_tetmesh *m, double side, uint8_t *fix, double *u)
{
    size_t v;
    grid_boundary(m, side, fix);
    for (v = 0; v < m->nv; v++) {
        const double *x = m->V + 3 * v;
        double dx = x[0] - 0.5 * side, dy = x[1] - 0.5 * side, dz = x[2] - 0.5 * side;
        u[v] = fix[v] ? 1.0 : 0.0;
        if (!fix[v] && dx * dx + dy * dy + dz * dz <= 0.04 * side * side) {
            fix[v] = 1;
            u[v] = 0.0;
        }
    }
}

static size_t count_edges(const svam_tetmesh *m)
{
    /* edges = pairs (i<j) sharing a tet: count through a sorted list of keys */
    size_t n = 6 * m->nt, t, k, e = 0;
    uint64_t *key = (uint64_t *)malloc(n * sizeof(uint64_t));
    int a, b;
    if (!key)
        return 0;
    k = 0;
    for (t = 0; t < m->nt; t++)
        for (a = 0; a < 4; a++)
            for (b = a + 1; b < 4; b++) {
                uint64_t i = m->T[4 * t + a], j = m->T[4 * t + b];
                key[k++] = i < j ? (i << 32 | j) : (j << 32 | i);
            }
    {
        size_t gap, i, j;
        for (gap = n / 2; gap > 0; gap /= 2)
            for (i = gap; i < n; i++) {
                uint64_t v = key[i];
                for (j = i; j >= gap && key[j - gap] > v; j -= gap)
                    key[j] = key[j - gap];
                key[j] = v;
            }
    }
    for (t = 0; t < n; t++)
        e += t == 0 || key[t] != key[t - 1];
    free(key);
    return e;
}

/* ---- stiffness matrix invariants ------------------------------------------------------ */

TEST(fem_stiffness_of_the_unit_tet_is_the_reference_element_matrix)
{
    static const double V[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    static const uint32_t T[4] = {0, 1, 2, 3};
    static const double want[4][4] = {{0.5, -1.0 / 6, -1.0 / 6, -1.0 / 6},
                                      {-1.0 / 6, 1.0 / 6, 0, 0},
                                      {-1.0 / 6, 0, 1.0 / 6, 0},
                                      {-1.0 / 6, 0, 0, 1.0 / 6}};
    svam_tetmesh m;
    svam_csr K;
    svam_ctx ctx;
    test_alloc ta;
    size_t i, k;
    test_ctx_init(&ctx, &ta);
    memset(&m, 0, sizeof m);
    m.V = (double *)V;
    m.T = (uint32_t *)T;
    m.nv = 4;
    m.nt = 1;
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_OK);
    CHECK(K.n == 4 && K.nnz == 16);
    for (i = 0; i < 4; i++)
        for (k = K.rowptr[i]; k < K.rowptr[i + 1]; k++)
            CHECK_NEAR(K.val[k], want[i][K.col[k]], 1e-15);
    svam_csr_free(&ctx, &K);
    CHECK_NO_LEAKS(&ta);
}

TEST(fem_stiffness_is_bitwise_symmetric_with_sorted_edge_pattern_and_positive_diagonal)
{
    svam_tetmesh m;
    svam_csr K;
    svam_ctx ctx;
    test_alloc ta;
    size_t i, k, asym = 0, unsorted = 0, baddiag = 0;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(7, 6, 5, 0.3, 0.2, 3u, &m) == 0);
    CHECK(fem_mesh_shuffle(&m, 9u) == 0);
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_OK);
    CHECK(K.n == m.nv);
    CHECK(K.nnz == m.nv + 2 * count_edges(&m));
    for (i = 0; i < K.n; i++) {
        int diag = 0;
        for (k = K.rowptr[i]; k < K.rowptr[i + 1]; k++) {
            uint32_t j = K.col[k];
            size_t q;
            int found = 0;
            if (k > K.rowptr[i] && K.col[k - 1] >= j)
                unsorted++;
            if (j == i) {
                diag = 1;
                baddiag += !(K.val[k] > 0.0);
            }
            for (q = K.rowptr[j]; q < K.rowptr[j + 1]; q++)
                if (K.col[q] == i)
                    found = memcmp(&K.val[q], &K.val[k], sizeof(double)) == 0;
            asym += !found;
        }
        baddiag += !diag;
    }
    CHECK_MSG(asym == 0, "%lu entries without a bitwise-equal transpose", (unsigned long)asym);
    CHECK(unsorted == 0);
    CHECK(baddiag == 0);
    svam_csr_free(&ctx, &K);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

TEST(fem_constants_are_in_the_null_space_and_rows_sum_to_zero)
{
    svam_tetmesh m;
    svam_csr K;
    svam_ctx ctx;
    double *one, *y, maxdiag = 0.0, worst = 0.0;
    size_t i, k;
    svam_ctx_init(&ctx);
    CHECK(fem_shell_mesh(6, 3, 0.5, 1.0, &m, NULL) == 0);
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_OK);
    one = (double *)malloc(K.n * sizeof(double));
    y = (double *)malloc(K.n * sizeof(double));
    for (i = 0; i < K.n; i++)
        one[i] = 1.0;
    svam_csr_mul(&K, one, y);
    for (i = 0; i < K.n; i++) {
        double rs = 0.0;
        for (k = K.rowptr[i]; k < K.rowptr[i + 1]; k++) {
            rs += K.val[k];
            if (K.col[k] == i && K.val[k] > maxdiag)
                maxdiag = K.val[k];
        }
        if (fabs(y[i]) > worst)
            worst = fabs(y[i]);
        if (fabs(rs) > worst)
            worst = fabs(rs);
    }
    CHECK_MSG(worst <= 1e-14 * maxdiag, "|K 1| = %g vs max diagonal %g", worst, maxdiag);
    free(one);
    free(y);
    svam_csr_free(&ctx, &K);
    fem_mesh_free(&m);
}

TEST(fem_inverted_or_out_of_range_tets_are_reported_as_bad_mesh)
{
    svam_tetmesh m;
    svam_csr K;
    svam_ctx ctx;
    test_alloc ta;
    uint32_t s;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(3, 3, 3, 1.0, 0.0, 1u, &m) == 0);
    s = m.T[4 * 17 + 1];
    m.T[4 * 17 + 1] = m.T[4 * 17 + 2];
    m.T[4 * 17 + 2] = s;
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "tet 17 ") != NULL);
    CHECK(K.rowptr == NULL && K.n == 0);
    m.T[4 * 17 + 2] = m.T[4 * 17 + 1];
    m.T[4 * 17 + 1] = s;
    m.T[4 * 20 + 3] = (uint32_t)m.nv;
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_E_BAD_MESH);
    CHECK(strstr(ctx.message, "tet 20 ") != NULL);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

TEST(fem_gradient_of_a_linear_field_is_exact)
{
    svam_tetmesh m;
    svam_ctx ctx;
    double *u, *g, worst = 0.0;
    size_t v, t;
    int k;
    svam_ctx_init(&ctx);
    CHECK(fem_grid_mesh(4, 5, 3, 0.5, 0.2, 4u, &m) == 0);
    u = (double *)malloc(m.nv * sizeof(double));
    g = (double *)malloc(3 * m.nt * sizeof(double));
    for (v = 0; v < m.nv; v++)
        u[v] = linear_field(m.V + 3 * v);
    CHECK_STATUS(svam_fem_gradient(&ctx, &m, u, g), SVAM_OK);
    for (t = 0; t < m.nt; t++)
        for (k = 0; k < 3; k++)
            if (fabs(g[3 * t + k] - lin_b[k]) > worst)
                worst = fabs(g[3 * t + k] - lin_b[k]);
    CHECK_MSG(worst < 1e-12, "gradient error %g", worst);
    free(u);
    free(g);
    fem_mesh_free(&m);
}

/* ---- solves -------------------------------------------------------------------------- */

static double patch_error(svam_tetmesh *m, const uint8_t *fix, svam_precond pc)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    svam_solver_report r;
    double *u = (double *)malloc(m->nv * sizeof(double)), worst = 0.0;
    size_t v;
    test_ctx_init(&ctx, &ta);
    svam_solver_options_init(&o);
    svam_solver_report_init(&r);
    o.precond = pc;
    o.rel_tol = 1e-14;
    for (v = 0; v < m->nv; v++)
        u[v] = fix[v] ? linear_field(m->V + 3 * v) : 1e30; /* free entries must be ignored */
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, m, fix, u, &o, &r), SVAM_OK);
    CHECK(r.precond_used == pc);
    for (v = 0; v < m->nv; v++)
        if (fabs(u[v] - linear_field(m->V + 3 * v)) > worst)
            worst = fabs(u[v] - linear_field(m->V + 3 * v));
    free(u);
    CHECK_NO_LEAKS(&ta);
    return worst;
}

TEST(fem_patch_test_reproduces_a_linear_field_with_every_preconditioner)
{
    svam_tetmesh m;
    uint8_t *fix;
    int *layer;
    size_t v;
    int p;
    CHECK(fem_grid_mesh(14, 12, 13, 0.1, 0.2, 5u, &m) == 0);
    fix = (uint8_t *)malloc(m.nv);
    for (v = 0; v < m.nv; v++) { /* the grid is 1.4 × 1.2 × 1.3 */
        const double *x = m.V + 3 * v;
        fix[v] = x[0] <= 0.0 || x[1] <= 0.0 || x[2] <= 0.0 || x[0] >= 1.4 - 1e-12 ||
                 x[1] >= 1.2 - 1e-12 || x[2] >= 1.3 - 1e-12;
    }
    for (p = 0; p < 3; p++) {
        double e = patch_error(&m, fix, (svam_precond)p);
        CHECK_MSG(e <= 1e-10, "grid, preconditioner %d: error %g", p, e);
    }
    free(fix);
    fem_mesh_free(&m);
    CHECK(fem_shell_mesh(8, 5, 0.4, 1.0, &m, &layer) == 0);
    fix = (uint8_t *)malloc(m.nv);
    for (v = 0; v < m.nv; v++)
        fix[v] = layer[v] == 0 || layer[v] == 5;
    for (p = 0; p < 3; p++) {
        double e = patch_error(&m, fix, (svam_precond)p);
        CHECK_MSG(e <= 1e-10, "shell, preconditioner %d: error %g", p, e);
    }
    free(fix);
    free(layer);
    fem_mesh_free(&m);
}

static double capacitor_exact(double r, double r1, double r2)
{
    return (1.0 / r1 - 1.0 / r) / (1.0 / r1 - 1.0 / r2);
}

/* L2 error of the P1 solution against the exact potential, 4-point degree-2 rule. */
static double capacitor_l2_error(int n, int nr, double r1, double r2)
{
    static const double qa = 0.5854101966249685, qb = 0.1381966011250105;
    svam_tetmesh m;
    svam_ctx ctx;
    svam_solver_options o;
    int *layer;
    uint8_t *fix;
    double *u, err2 = 0.0;
    size_t v, t;
    svam_ctx_init(&ctx);
    if (fem_shell_mesh(n, nr, r1, r2, &m, &layer))
        return -1.0;
    fix = (uint8_t *)malloc(m.nv);
    u = (double *)malloc(m.nv * sizeof(double));
    for (v = 0; v < m.nv; v++) {
        fix[v] = layer[v] == 0 || layer[v] == nr;
        u[v] = layer[v] == nr ? 1.0 : 0.0;
    }
    svam_solver_options_init(&o);
    o.rel_tol = 1e-12;
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m, fix, u, &o, NULL), SVAM_OK);
    for (t = 0; t < m.nt; t++) {
        const uint32_t *T = m.T + 4 * t;
        const double *x0 = m.V + 3 * T[0];
        double e[3][3], vol, s = 0.0;
        int q, k, i;
        for (i = 0; i < 3; i++)
            for (k = 0; k < 3; k++)
                e[i][k] = m.V[3 * T[i + 1] + k] - x0[k];
        vol = (e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
               e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
               e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0])) / 6.0;
        for (q = 0; q < 4; q++) {
            double lam[4], x[3] = {0, 0, 0}, uh = 0.0, d;
            for (i = 0; i < 4; i++)
                lam[i] = i == q ? qa : qb;
            for (i = 0; i < 4; i++) {
                uh += lam[i] * u[T[i]];
                for (k = 0; k < 3; k++)
                    x[k] += lam[i] * m.V[3 * T[i] + k];
            }
            d = uh - capacitor_exact(sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), r1, r2);
            s += d * d;
        }
        err2 += 0.25 * vol * s;
    }
    free(fix);
    free(u);
    free(layer);
    fem_mesh_free(&m);
    return sqrt(err2);
}

TEST(fem_spherical_capacitor_l2_error_falls_fourfold_per_halving)
{
    double e[4];
    int i;
    for (i = 0; i < 4; i++)
        e[i] = capacitor_l2_error(4 << i, 2 << i, 0.5, 1.0);
    for (i = 0; i < 4; i++)
        printf("  capacitor n=%d: L2 error %.4g\n", 4 << i, e[i]);
    for (i = 0; i < 3; i++)
        CHECK_MSG(e[i + 1] > 0.0 && e[i] / e[i + 1] > 3.2,
                  "refinement %d: L2 error %g -> %g (ratio %.3f)", i, e[i], e[i + 1],
                  e[i] / e[i + 1]);
}

static double *svam_like_solve(svam_tetmesh *m, svam_precond pc, int threads, double tol,
                               svam_solver_report *r)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    uint8_t *fix = (uint8_t *)malloc(m->nv);
    double *u = (double *)malloc(m->nv * sizeof(double));
    test_ctx_init(&ctx, &ta);
    svam_solver_options_init(&o);
    svam_solver_report_init(r);
    o.precond = pc;
    o.threads = threads;
    o.rel_tol = tol;
    svam_like_bc(m, 1.0, fix, u);
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, m, fix, u, &o, r), SVAM_OK);
    free(fix);
    CHECK_NO_LEAKS(&ta);
    return u;
}

TEST(fem_every_preconditioner_gives_the_same_solution)
{
    svam_tetmesh m;
    svam_solver_report r[3];
    double *u[3], worst = 0.0;
    size_t v;
    int p;
    CHECK(fem_grid_mesh(20, 20, 20, 0.05, 0.15, 8u, &m) == 0);
    for (p = 0; p < 3; p++) {
        u[p] = svam_like_solve(&m, (svam_precond)p, 2, 1e-11, &r[p]);
        CHECK(r[p].precond_used == (svam_precond)p);
        CHECK(r[p].rel_residual <= 1e-11);
    }
    CHECK(r[2].amg_levels >= 2);
    CHECK(r[2].iterations < r[1].iterations && r[1].iterations < r[0].iterations);
    for (v = 0; v < m.nv; v++)
        for (p = 1; p < 3; p++)
            if (fabs(u[p][v] - u[0][v]) > worst)
                worst = fabs(u[p][v] - u[0][v]);
    CHECK_MSG(worst < 1e-8, "solutions differ by %g", worst);
    for (p = 0; p < 3; p++)
        free(u[p]);
    fem_mesh_free(&m);
}

TEST(fem_solves_are_byte_identical_whatever_the_thread_count)
{
    svam_tetmesh m;
    svam_solver_report r;
    double *a, *b, *c;
    CHECK(fem_grid_mesh(24, 22, 20, 0.045, 0.15, 2u, &m) == 0);
    CHECK(fem_mesh_shuffle(&m, 3u) == 0);
    a = svam_like_solve(&m, SVAM_PRECOND_AMG, 2, 1e-8, &r);
    b = svam_like_solve(&m, SVAM_PRECOND_AMG, 2, 1e-8, &r);
    c = svam_like_solve(&m, SVAM_PRECOND_AMG, 3, 1e-8, &r);
    CHECK(memcmp(a, b, m.nv * sizeof(double)) == 0);
    CHECK(memcmp(a, c, m.nv * sizeof(double)) == 0);
    free(c);
    c = svam_like_solve(&m, SVAM_PRECOND_AMG, 1, 1e-8, &r);
    CHECK(memcmp(a, c, m.nv * sizeof(double)) == 0);
    free(a);
    free(b);
    free(c);
    fem_mesh_free(&m);
}

/* On a plain Kuhn grid half the stored couplings are exact zeros: AMG drops them from its
 * prolongator, products and cycle pattern. The answer must still be Jacobi-PCG's, and the
 * same bits on any number of threads. */
TEST(fem_amg_on_a_grid_with_exact_zero_couplings_matches_jacobi_on_any_thread_count)
{
    svam_tetmesh m;
    svam_solver_report r, rj;
    double *a, *b, *c, *j, worst = 0.0;
    size_t v;
    CHECK(fem_grid_mesh(23, 21, 20, 0.045, 0.0, 1u, &m) == 0);
    a = svam_like_solve(&m, SVAM_PRECOND_AMG, 2, 1e-11, &r);
    CHECK(r.precond_used == SVAM_PRECOND_AMG && r.amg_levels >= 2);
    j = svam_like_solve(&m, SVAM_PRECOND_JACOBI, 2, 1e-11, &rj);
    CHECK(r.iterations * 4 < rj.iterations);
    b = svam_like_solve(&m, SVAM_PRECOND_AMG, 1, 1e-11, &r);
    c = svam_like_solve(&m, SVAM_PRECOND_AMG, 3, 1e-11, &r);
    CHECK(memcmp(a, b, m.nv * sizeof(double)) == 0);
    CHECK(memcmp(a, c, m.nv * sizeof(double)) == 0);
    for (v = 0; v < m.nv; v++)
        if (fabs(a[v] - j[v]) > worst)
            worst = fabs(a[v] - j[v]);
    CHECK_MSG(worst < 1e-8, "AMG and Jacobi differ by %g", worst);
    free(a);
    free(b);
    free(c);
    free(j);
    fem_mesh_free(&m);
}

/* The in-place compaction keeps exactly the nonzeros and the diagonal, in order, whatever
 * the number of threads (a plain grid: blocks with and without zeros). */
TEST(fem_dropping_exact_zeros_keeps_every_nonzero_and_the_diagonal_in_row_order)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    svam_csr K, C;
    svam__team *team = NULL;
    size_t i, k, d;
    int threads;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(22, 20, 19, 0.05, 0.0, 1u, &m) == 0);
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_OK);
    for (threads = 1; threads <= 3; threads += 2) {
        CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &C), SVAM_OK);
        CHECK_STATUS(svam__team_create(&ctx, threads, &team), SVAM_OK);
        CHECK_STATUS(svam__csr_drop_zeros(&ctx, team, &C), SVAM_OK);
        svam__team_destroy(&ctx, team);
        CHECK(C.rowptr[0] == 0 && C.rowptr[C.n] == C.nnz && C.nnz < K.nnz);
        for (i = 0, d = 0; i < K.n; i++)
            for (k = K.rowptr[i]; k < K.rowptr[i + 1]; k++) {
                if (K.val[k] == 0.0 && K.col[k] != i)
                    continue;
                CHECK(d < C.rowptr[i + 1] && d >= C.rowptr[i]);
                CHECK(C.col[d] == K.col[k] && C.val[d] == K.val[k]);
                d++;
            }
        CHECK(d == C.nnz);
        svam_csr_free(&ctx, &C);
    }
    svam_csr_free(&ctx, &K);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

/* K is bitwise symmetric with sorted rows, so its transpose is K itself, array for array,
 * on any number of threads (several row blocks, so the members' pieces must line up). */
TEST(fem_transpose_of_the_stiffness_matrix_is_itself_on_any_thread_count)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    svam_csr K, Kt;
    svam__team *team = NULL;
    int threads;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(22, 20, 19, 0.05, 0.15, 3u, &m) == 0);
    CHECK_STATUS(svam_fem_assemble_laplace(&ctx, &m, &K), SVAM_OK);
    CHECK(K.n > 2 * SVAM__BLOCK);
    for (threads = 1; threads <= 3; threads++) {
        CHECK_STATUS(svam__team_create(&ctx, threads, &team), SVAM_OK);
        CHECK_STATUS(svam__csr_transpose(&ctx, team, &K, K.n, K.n, &Kt), SVAM_OK);
        svam__team_destroy(&ctx, team);
        CHECK(Kt.n == K.n && Kt.nnz == K.nnz);
        CHECK(memcmp(Kt.rowptr, K.rowptr, (K.n + 1) * sizeof(size_t)) == 0);
        CHECK(memcmp(Kt.col, K.col, K.nnz * sizeof(uint32_t)) == 0);
        CHECK(memcmp(Kt.val, K.val, K.nnz * sizeof(double)) == 0);
        svam_csr_free(&ctx, &Kt);
    }
    svam_csr_free(&ctx, &K);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

/* Kershaw-type 4×4 SPD matrices on which IC(0) meets a negative pivot. */
static void kershaw(double d, svam_csr *A, size_t *rowptr, uint32_t *col, double *val)
{
    static const double off[4][4] = {{0, -2, 0, 2}, {-2, 0, -2, 0}, {0, -2, 0, -2}, {2, 0, -2, 0}};
    size_t i, j, k = 0;
    rowptr[0] = 0;
    for (i = 0; i < 4; i++) {
        for (j = 0; j < 4; j++)
            if (i == j || off[i][j] != 0.0) {
                col[k] = (uint32_t)j;
                val[k++] = i == j ? d : off[i][j];
            }
        rowptr[i + 1] = k;
    }
    A->n = 4;
    A->nnz = k;
    A->rowptr = rowptr;
    A->col = col;
    A->val = val;
}

TEST(fem_ic0_breakdown_shifts_the_diagonal_or_falls_back_to_jacobi)
{
    static const double b[4] = {1, 2, 3, 4};
    size_t rowptr[5];
    uint32_t col[16];
    double val[16], x[4], y[4];
    svam_csr A;
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    svam_solver_report r;
    int i;
    test_ctx_init(&ctx, &ta);
    svam_solver_options_init(&o);
    o.precond = SVAM_PRECOND_IC0;
    o.rel_tol = 1e-12;
    /* d = 3: every shift up to 0.1 breaks down -> Jacobi */
    kershaw(3.0, &A, rowptr, col, val);
    memset(x, 0, sizeof x);
    svam_solver_report_init(&r);
    CHECK_STATUS(svam_fem_pcg(&ctx, &A, b, x, &o, &r), SVAM_OK);
    CHECK(r.precond_used == SVAM_PRECOND_JACOBI);
    svam_csr_mul(&A, x, y);
    for (i = 0; i < 4; i++)
        CHECK_NEAR(y[i], b[i], 1e-10);
    /* d = 3.3: breaks down unshifted, works with the 0.1 shift */
    kershaw(3.3, &A, rowptr, col, val);
    memset(x, 0, sizeof x);
    svam_solver_report_init(&r);
    CHECK_STATUS(svam_fem_pcg(&ctx, &A, b, x, &o, &r), SVAM_OK);
    CHECK(r.precond_used == SVAM_PRECOND_IC0 && r.ic0_shifted == 1);
    svam_csr_mul(&A, x, y);
    for (i = 0; i < 4; i++)
        CHECK_NEAR(y[i], b[i], 1e-10);
    CHECK_NO_LEAKS(&ta);
}

typedef struct cancel_at {
    int calls, at;
    double last;
    int monotone;
} cancel_at;

static int cancel_kth(void *user, const char *stage, double fraction)
{
    cancel_at *c = (cancel_at *)user;
    CHECK(strcmp(stage, "fem") == 0);
    if (fraction < c->last)
        c->monotone = 0;
    c->last = fraction;
    return ++c->calls >= c->at;
}

/* Cancel at the 1st (start), 2nd (after assembly), 3rd (after setup) and 4th (during the
 * iterations) progress report, with every preconditioner. */
TEST(fem_progress_callback_cancels_the_solve_without_leaks)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    uint8_t *fix;
    double *u, *u0;
    cancel_at c;
    int p, at;
    CHECK(fem_grid_mesh(12, 12, 12, 1.0 / 12, 0.1, 6u, &m) == 0);
    fix = (uint8_t *)malloc(m.nv);
    u = (double *)malloc(m.nv * sizeof(double));
    u0 = (double *)malloc(m.nv * sizeof(double));
    svam_like_bc(&m, 1.0, fix, u0);
    for (p = 0; p < 3; p++)
        for (at = 1; at <= 4; at++) {
            test_ctx_init(&ctx, &ta);
            memset(&c, 0, sizeof c);
            c.at = at;
            c.monotone = 1;
            ctx.progress = cancel_kth;
            ctx.progress_user = &c;
            svam_solver_options_init(&o);
            o.precond = (svam_precond)p;
            o.rel_tol = 1e-14;
            memcpy(u, u0, m.nv * sizeof(double));
            CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m, fix, u, &o, NULL), SVAM_E_CANCELLED);
            CHECK(c.calls == at && c.monotone);
            CHECK(memcmp(u, u0, m.nv * sizeof(double)) == 0);
            CHECK_NO_LEAKS(&ta);
        }
    free(fix);
    free(u);
    free(u0);
    fem_mesh_free(&m);
}

TEST(fem_iteration_cap_reports_not_converged_with_the_residual)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    svam_solver_report r;
    uint8_t *fix;
    double *u;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(8, 8, 8, 0.125, 0.1, 6u, &m) == 0);
    fix = (uint8_t *)malloc(m.nv);
    u = (double *)malloc(m.nv * sizeof(double));
    svam_like_bc(&m, 1.0, fix, u);
    svam_solver_options_init(&o);
    o.precond = SVAM_PRECOND_JACOBI;
    o.max_iter = 3;
    svam_solver_report_init(&r);
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m, fix, u, &o, &r), SVAM_E_NOT_CONVERGED);
    CHECK(strstr(ctx.message, "relative residual") != NULL);
    CHECK(r.iterations == 3 && r.rel_residual > 1e-8);
    o.max_iter = 0;
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m, fix, u, &o, &r), SVAM_E_INVALID_ARG);
    free(fix);
    free(u);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

/* Fail each allocation of one solve in turn; returns how many misbehaved. */
static int nomem_sweep(const svam_tetmesh *m, const uint8_t *fix, const double *u0,
                       svam_precond p)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    double *u = (double *)malloc(m->nv * sizeof(double));
    long k, total;
    int bad = 0;
    svam_solver_options_init(&o);
    o.precond = p;
    test_ctx_init(&ctx, &ta);
    memcpy(u, u0, m->nv * sizeof(double));
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, m, fix, u, &o, NULL), SVAM_OK);
    total = ta.total_allocs;
    CHECK(total > 5);
    for (k = 1; k <= total; k++) {
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        memcpy(u, u0, m->nv * sizeof(double));
        st = svam_fem_solve_laplace(&ctx, m, fix, u, &o, NULL);
        if (st != SVAM_E_NOMEM || ta.live_blocks != 0 ||
            memcmp(u, u0, m->nv * sizeof(double)) != 0) {
            if (bad < 5)
                printf("  precond %d, failing allocation %ld: %s, %ld blocks live (%s)\n",
                       (int)p, k, svam_status_name(st), ta.live_blocks, ctx.message);
            bad++;
        }
    }
    free(u);
    return bad;
}

/* The jittered grid for every preconditioner; the plain grid (exact zero couplings, so
 * AMG compacts its cycle pattern) for AMG. */
TEST(fem_allocation_failure_at_every_step_returns_nomem_and_leaks_nothing)
{
    svam_tetmesh m;
    uint8_t *fix;
    double *u0;
    int p, g, bad = 0;
    for (g = 0; g < 2; g++) {
        CHECK(fem_grid_mesh(11, 10, 10, 0.1, g == 0 ? 0.1 : 0.0, 6u, &m) == 0);
        fix = (uint8_t *)malloc(m.nv);
        u0 = (double *)malloc(m.nv * sizeof(double));
        svam_like_bc(&m, 1.0, fix, u0);
        for (p = g == 0 ? 0 : 2; p < 3; p++)
            bad += nomem_sweep(&m, fix, u0, (svam_precond)p);
        free(fix);
        free(u0);
        fem_mesh_free(&m);
    }
    CHECK_MSG(bad == 0, "%d injected failures misbehaved", bad);
}

static void check_v_cycle_symmetric_positive(double jitter)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    svam__team *team = NULL;
    svam__amg *amg = NULL;
    svam__kern kn;
    svam_csr K;
    double *x, *y, *bx, *by, xby, ybx, xbx;
    size_t i, n;
    unsigned s = 1u;
    test_ctx_init(&ctx, &ta);
    CHECK(fem_grid_mesh(20, 18, 16, 0.05, jitter, 4u, &m) == 0);
    {
        uint32_t *map = (uint32_t *)malloc(m.nv * sizeof(uint32_t));
        uint8_t *fix = (uint8_t *)malloc(m.nv);
        double *u = (double *)malloc(m.nv * sizeof(double)), *rhs;
        size_t v;
        svam_like_bc(&m, 0.8, fix, u);
        for (v = 0, n = 0; v < m.nv; v++)
            map[v] = fix[v] ? SVAM__NONE : (uint32_t)n++;
        rhs = (double *)calloc(n, sizeof(double));
        CHECK_STATUS(svam__team_create(&ctx, 2, &team), SVAM_OK);
        CHECK_STATUS(svam__assemble(&ctx, team, &m, map, n, u, rhs, &K), SVAM_OK);
        free(map);
        free(fix);
        free(u);
        free(rhs);
    }
    CHECK_STATUS(svam__amg_setup(&ctx, team, &K, &amg), SVAM_OK);
    CHECK(svam__amg_levels(amg) >= 2);
    kn.team = team;
    kn.partial = (double *)malloc(2 * svam__nblocks(n) * sizeof(double));
    x = (double *)malloc(n * sizeof(double));
    y = (double *)malloc(n * sizeof(double));
    bx = (double *)malloc(n * sizeof(double));
    by = (double *)malloc(n * sizeof(double));
    for (i = 0; i < n; i++) {
        s = s * 1103515245u + 12345u;
        x[i] = (double)(s >> 8) / 16777216.0 - 0.5;
        s = s * 1103515245u + 12345u;
        y[i] = (double)(s >> 8) / 16777216.0 - 0.5;
    }
    svam__amg_apply(amg, &kn, x, bx);
    svam__amg_apply(amg, &kn, y, by);
    xby = ybx = xbx = 0.0;
    for (i = 0; i < n; i++) {
        xby += x[i] * by[i];
        ybx += y[i] * bx[i];
        xbx += x[i] * bx[i];
    }
    CHECK_MSG(fabs(xby - ybx) <= 1e-12 * fabs(xbx), "x.By = %.17g, y.Bx = %.17g", xby, ybx);
    CHECK(xbx > 0.0);
    free(x);
    free(y);
    free(bx);
    free(by);
    free(kn.partial);
    svam__amg_free(&ctx, amg);
    svam_csr_free(&ctx, &K);
    svam__team_destroy(&ctx, team);
    fem_mesh_free(&m);
    CHECK_NO_LEAKS(&ta);
}

TEST(fem_amg_v_cycle_is_a_symmetric_positive_operator)
{
    check_v_cycle_symmetric_positive(0.15);
}

/* Exact zero couplings: the cycle runs on its own compacted pattern. */
TEST(fem_amg_v_cycle_is_symmetric_positive_on_a_grid_with_exact_zero_couplings)
{
    check_v_cycle_symmetric_positive(0.0);
}

TEST(fem_vertices_in_no_tet_are_not_unknowns_and_get_zero)
{
    svam_tetmesh m, m2;
    svam_ctx ctx;
    svam_solver_report r;
    uint8_t *fix;
    double *u;
    size_t v;
    svam_ctx_init(&ctx);
    CHECK(fem_grid_mesh(5, 5, 5, 0.2, 0.0, 1u, &m) == 0);
    m2 = m;
    m2.nv = m.nv + 1;
    m2.V = (double *)malloc(3 * m2.nv * sizeof(double));
    memcpy(m2.V, m.V, 3 * m.nv * sizeof(double));
    m2.V[3 * m.nv] = m2.V[3 * m.nv + 1] = m2.V[3 * m.nv + 2] = 0.5;
    fix = (uint8_t *)malloc(m2.nv);
    u = (double *)malloc(m2.nv * sizeof(double));
    grid_boundary(&m2, 1.0, fix);
    for (v = 0; v < m2.nv; v++)
        u[v] = fix[v] ? linear_field(m2.V + 3 * v) : 7.0;
    svam_solver_report_init(&r);
    CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m2, fix, u, NULL, &r), SVAM_OK);
    CHECK(r.unknowns == 4 * 4 * 4);
    CHECK(u[m.nv] == 0.0);
    CHECK_NEAR(u[1 + 6 * (1 + 6 * 1)], linear_field(m2.V + 3 * (1 + 6 * (1 + 6 * 1))), 1e-7);
    free(m2.V);
    free(fix);
    free(u);
    fem_mesh_free(&m);
}

/* Two disjoint grids; only the first has Dirichlet vertices. The second is singular but
 * consistent (zero right-hand side): every preconditioner leaves it at u = 0. */
TEST(fem_a_mesh_piece_without_dirichlet_vertices_gets_zero)
{
    svam_tetmesh a, b, m;
    svam_ctx ctx;
    test_alloc ta;
    uint8_t *fix;
    double *u;
    size_t v, i;
    int p;
    CHECK(fem_grid_mesh(12, 12, 12, 1.0 / 12, 0.1, 1u, &a) == 0);
    CHECK(fem_grid_mesh(12, 12, 12, 1.0 / 12, 0.1, 2u, &b) == 0);
    memset(&m, 0, sizeof m);
    m.nv = a.nv + b.nv;
    m.nt = a.nt + b.nt;
    m.V = (double *)malloc(3 * m.nv * sizeof(double));
    m.T = (uint32_t *)malloc(4 * m.nt * sizeof(uint32_t));
    memcpy(m.V, a.V, 3 * a.nv * sizeof(double));
    for (i = 0; i < 3 * b.nv; i++)
        m.V[3 * a.nv + i] = b.V[i] + (i % 3 == 0 ? 2.0 : 0.0);
    memcpy(m.T, a.T, 4 * a.nt * sizeof(uint32_t));
    for (i = 0; i < 4 * b.nt; i++)
        m.T[4 * a.nt + i] = b.T[i] + (uint32_t)a.nv;
    fix = (uint8_t *)calloc(m.nv, 1);
    u = (double *)calloc(m.nv, sizeof(double));
    grid_boundary(&a, 1.0, fix);
    for (p = 0; p < 3; p++) {
        svam_solver_options o;
        svam_solver_report r;
        double worst = 0.0;
        test_ctx_init(&ctx, &ta);
        svam_solver_options_init(&o);
        svam_solver_report_init(&r);
        o.precond = (svam_precond)p;
        for (v = 0; v < m.nv; v++)
            u[v] = fix[v] ? linear_field(m.V + 3 * v) : 5.0;
        CHECK_STATUS(svam_fem_solve_laplace(&ctx, &m, fix, u, &o, &r), SVAM_OK);
        CHECK(r.precond_used == (svam_precond)p);
        for (v = a.nv; v < m.nv; v++)
            CHECK(u[v] == 0.0);
        for (v = 0; v < a.nv; v++)
            if (fabs(u[v] - linear_field(m.V + 3 * v)) > worst)
                worst = fabs(u[v] - linear_field(m.V + 3 * v));
        CHECK_MSG(worst < 1e-6, "preconditioner %d: error %g on the tied piece", p, worst);
        CHECK_NO_LEAKS(&ta);
    }
    free(fix);
    free(u);
    fem_mesh_free(&m);
    fem_mesh_free(&a);
    fem_mesh_free(&b);
}

TEST(fem_pcg_refuses_a_non_positive_diagonal_with_every_preconditioner)
{
    size_t rowptr[3] = {0, 2, 4};
    uint32_t col[4] = {0, 1, 0, 1};
    double val[4] = {2.0, -1.0, -1.0, -3.0}, b[2] = {1.0, 1.0}, x[2];
    svam_csr A;
    svam_ctx ctx;
    test_alloc ta;
    svam_solver_options o;
    int p;
    test_ctx_init(&ctx, &ta);
    A.n = 2;
    A.nnz = 4;
    A.rowptr = rowptr;
    A.col = col;
    A.val = val;
    for (p = 0; p < 3; p++) {
        svam_solver_options_init(&o);
        o.precond = (svam_precond)p;
        x[0] = x[1] = 0.0;
        CHECK_STATUS(svam_fem_pcg(&ctx, &A, b, x, &o, NULL), SVAM_E_INVALID_ARG);
        CHECK(strstr(ctx.message, "row 1") != NULL);
    }
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(fem_stiffness_of_the_unit_tet_is_the_reference_element_matrix),
    T(fem_stiffness_is_bitwise_symmetric_with_sorted_edge_pattern_and_positive_diagonal),
    T(fem_constants_are_in_the_null_space_and_rows_sum_to_zero),
    T(fem_inverted_or_out_of_range_tets_are_reported_as_bad_mesh),
    T(fem_gradient_of_a_linear_field_is_exact),
    T(fem_patch_test_reproduces_a_linear_field_with_every_preconditioner),
    T(fem_spherical_capacitor_l2_error_falls_fourfold_per_halving),
    T(fem_every_preconditioner_gives_the_same_solution),
    T(fem_solves_are_byte_identical_whatever_the_thread_count),
    T(fem_amg_on_a_grid_with_exact_zero_couplings_matches_jacobi_on_any_thread_count),
    T(fem_dropping_exact_zeros_keeps_every_nonzero_and_the_diagonal_in_row_order),
    T(fem_transpose_of_the_stiffness_matrix_is_itself_on_any_thread_count),
    T(fem_ic0_breakdown_shifts_the_diagonal_or_falls_back_to_jacobi),
    T(fem_progress_callback_cancels_the_solve_without_leaks),
    T(fem_iteration_cap_reports_not_converged_with_the_residual),
    T(fem_allocation_failure_at_every_step_returns_nomem_and_leaks_nothing),
    T(fem_amg_v_cycle_is_a_symmetric_positive_operator),
    T(fem_amg_v_cycle_is_symmetric_positive_on_a_grid_with_exact_zero_couplings),
    T(fem_vertices_in_no_tet_are_not_unknowns_and_get_zero),
    T(fem_a_mesh_piece_without_dirichlet_vertices_gets_zero),
    T(fem_pcg_refuses_a_non_positive_diagonal_with_every_preconditioner),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
