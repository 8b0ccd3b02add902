/* tests/voronoi/test_voronoi.c — Delaunay validity by exact predicates on random and
 * degenerate point sets; Voronoi cells closed, outward, partitioning the box. */
#include "harness.h"
#include "svam/voronoi.h"
#include "svam/predicates.h"
#include "svam/mesh.h"
#include "svam/tet.h"
#include "voronoi/filter.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

static uint64_t rng_state;
static double urand(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static double tet_vol(const double *V, const uint32_t *t)
{
    const double *a = V + 3 * t[0], *b = V + 3 * t[1], *c = V + 3 * t[2], *d = V + 3 * t[3];
    double u[3], v[3], w[3];
    int k;
    for (k = 0; k < 3; k++) {
        u[k] = b[k] - a[k];
        v[k] = c[k] - a[k];
        w[k] = d[k] - a[k];
    }
    return (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
            u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0;
}

/* Exact validity: positive tets, symmetric adjacency, locally Delaunay internal faces
 * (perturbed when ids are the input ids: sos != 0), convex closed hull containing every
 * vertex. Returns the total volume; *hullvol receives the volume enclosed by the hull
 * faces (divergence theorem). */
static double check_delaunay(const svam_delaunay *d, int sos, double *hullvol)
{
    size_t t, nhull = 0, i;
    int k;
    double vol = 0, hv = 0;
    int bad_orient = 0, bad_adj = 0, bad_del = 0, bad_hull = 0;
    for (t = 0; t < d->nt; t++) {
        const uint32_t *v = d->T + 4 * t;
        if (svam_orient3d(d->V + 3 * v[0], d->V + 3 * v[1], d->V + 3 * v[2], d->V + 3 * v[3]) <= 0)
            bad_orient++;
        vol += tet_vol(d->V, v);
        for (k = 0; k < 4; k++) {
            int32_t u = d->N[4 * t + k];
            if (u < 0) {
                /* hull face: face k with the orientation seen from outside */
                uint32_t f[3], m = 0, j;
                const double *a, *b, *c;
                for (j = 0; j < 4; j++)
                    if ((int)j != k)
                        f[m++] = v[j];
                if (k % 2 == 1) { uint32_t x = f[0]; f[0] = f[1]; f[1] = x; }
                /* (f0,f1,f2) now has the tet's vertex k on its negative side */
                a = d->V + 3 * f[0];
                b = d->V + 3 * f[1];
                c = d->V + 3 * f[2];
                if (svam_orient3d(a, b, c, d->V + 3 * v[k]) >= 0)
                    bad_hull++;
                hv += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                       a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
                nhull++;
                if (nhull < 400)
                    for (i = 0; i < d->nv; i++)
                        if (svam_orient3d(a, b, c, d->V + 3 * i) > 0)
                            bad_hull++;
                continue;
            }
            {
                const uint32_t *w = d->T + 4 * (size_t)u;
                int back = -1, j, shared = 0;
                uint32_t opp = 0;
                for (j = 0; j < 4; j++)
                    if (d->N[4 * (size_t)u + j] == (int32_t)t)
                        back = j;
                if (back < 0) {
                    bad_adj++;
                    continue;
                }
                opp = w[back];
                for (j = 0; j < 4; j++) {
                    int m;
                    for (m = 0; m < 4; m++)
                        shared += (m != k && j != back && v[m] == w[j]);
                }
                if (shared != 3)
                    bad_adj++;
                if (sos) {
                    const double *q[5];
                    uint64_t id[5];
                    for (j = 0; j < 4; j++) {
                        q[j] = d->V + 3 * v[j];
                        id[j] = v[j];
                    }
                    q[4] = d->V + 3 * opp;
                    id[4] = opp;
                    if (svam_insphere_sos(q, id) > 0)
                        bad_del++;
                } else if (svam_insphere(d->V + 3 * v[0], d->V + 3 * v[1], d->V + 3 * v[2],
                                         d->V + 3 * v[3], d->V + 3 * opp) > 0) {
                    bad_del++;
                }
            }
        }
    }
    CHECK_MSG(bad_orient == 0, "%d tets not positively oriented", bad_orient);
    CHECK_MSG(bad_adj == 0, "%d bad adjacencies", bad_adj);
    CHECK_MSG(bad_del == 0, "%d faces not locally Delaunay", bad_del);
    CHECK_MSG(bad_hull == 0, "%d hull faces not convex", bad_hull);
    *hullvol = hv;
    return vol;
}

/* Sorted list of sorted tets, for comparing two triangulations. */
static int cmp_tet(const void *a, const void *b)
{
    return memcmp(a, b, 4 * sizeof(uint32_t)) < 0 ? -1 : memcmp(a, b, 4 * sizeof(uint32_t)) > 0;
}
static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}
static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return (x > y) - (x < y);
}
static uint32_t *canonical_tets(const uint32_t *T, size_t nt)
{
    uint32_t *c = malloc(4 * nt * sizeof *c + 1);
    size_t t;
    memcpy(c, T, 4 * nt * sizeof *c);
    for (t = 0; t < nt; t++)
        qsort(c + 4 * t, 4, sizeof *c, cmp_u32);
    /* compare as big-endian-ish tuples: qsort by lexicographic uint32 order */
    for (t = 0; t < nt; t++) {
        int k;
        for (k = 0; k < 4; k++) {
            uint32_t x = c[4 * t + k];
            unsigned char *p = (unsigned char *)&c[4 * t + k];
            p[0] = (unsigned char)(x >> 24);
            p[1] = (unsigned char)(x >> 16);
            p[2] = (unsigned char)(x >> 8);
            p[3] = (unsigned char)x;
        }
    }
    qsort(c, nt, 4 * sizeof *c, cmp_tet);
    return c;
}

static void run_and_check(const double *P, size_t n, double want_vol, size_t want_nv)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_delaunay d, d2;
    svam_delaunay_options o;
    double vol, hv;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_delaunay3d(&ctx, P, n, NULL, &d), SVAM_OK);
    CHECK_MSG(d.nv == want_nv, "nv %zu want %zu", d.nv, want_nv);
    vol = check_delaunay(&d, d.ndup == 0, &hv);
    CHECK_NEAR(vol, hv, 1e-9 * fabs(hv));
    if (want_vol > 0)
        CHECK_NEAR(vol, want_vol, 1e-9 * want_vol);
    /* the perturbation depends on point ids only: insertion order must not matter */
    if (d.ndup == 0 && n <= 3000) {
        svam_delaunay_options_init(&o);
        o.no_sort = 1;
        CHECK_STATUS(svam_delaunay3d(&ctx, P, n, &o, &d2), SVAM_OK);
        CHECK(d2.nt == d.nt);
        if (d2.nt == d.nt) {
            uint32_t *a = canonical_tets(d.T, d.nt), *b = canonical_tets(d2.T, d2.nt);
            CHECK(memcmp(a, b, 4 * d.nt * sizeof *a) == 0);
            free(a);
            free(b);
        }
        svam_delaunay_free(&ctx, &d2);
    }
    svam_delaunay_free(&ctx, &d);
    CHECK_NO_LEAKS(&ta);
}

TEST(delaunay_random_points_are_valid_and_fill_their_hull)
{
    size_t n = 3000, i;
    double *P = malloc(3 * n * sizeof *P);
    rng_state = 12345;
    for (i = 0; i < 3 * n; i++)
        P[i] = urand();
    run_and_check(P, n, 0, n);
    free(P);
}

static double *lattice(int m, size_t *n)
{
    double *P = malloc(3 * (size_t)m * m * m * sizeof *P);
    int i, j, k;
    size_t c = 0;
    for (i = 0; i < m; i++)
        for (j = 0; j < m; j++)
            for (k = 0; k < m; k++) {
                P[c++] = i;
                P[c++] = j;
                P[c++] = k;
            }
    *n = c / 3;
    return P;
}

TEST(delaunay_empty_sphere_on_grid_points)
{
    size_t n;
    double *P = lattice(9, &n);
    run_and_check(P, n, 512.0, n);
    free(P);
}

TEST(delaunay_box_face_samples_have_no_flat_tets)
{
    /* a 12×8×5 box, every face sampled on a grid (all hull points coplanar in sixes) */
    size_t n = 0, cap = 4000;
    double *P = malloc(3 * cap * sizeof *P);
    int i, j, k;
    for (i = 0; i <= 12; i++)
        for (j = 0; j <= 8; j++)
            for (k = 0; k <= 5; k++)
                if (i == 0 || i == 12 || j == 0 || j == 8 || k == 0 || k == 5) {
                    P[3 * n] = i * 0.5;
                    P[3 * n + 1] = j * 0.5;
                    P[3 * n + 2] = k * 0.5;
                    n++;
                }
    run_and_check(P, n, 6.0 * 4.0 * 2.5, n);
    free(P);
}

TEST(delaunay_cospherical_cube_corners_and_sphere_lattice)
{
    double cube[27];
    size_t n = 0, i;
    int x, y, z;
    double *P = malloc(3 * 2000 * sizeof *P);
    for (i = 0; i < 8; i++) {
        cube[3 * i] = (double)(i & 1);
        cube[3 * i + 1] = (double)((i >> 1) & 1);
        cube[3 * i + 2] = (double)((i >> 2) & 1);
    }
    run_and_check(cube, 8, 1.0, 8);
    cube[24] = cube[25] = cube[26] = 0.5;
    run_and_check(cube, 9, 1.0, 9);
    /* integer points on x²+y²+z² = 5² and 9²: heavily cospherical and coplanar */
    for (x = -9; x <= 9; x++)
        for (y = -9; y <= 9; y++)
            for (z = -9; z <= 9; z++)
                if (x * x + y * y + z * z == 25 || x * x + y * y + z * z == 81) {
                    P[3 * n] = x;
                    P[3 * n + 1] = y;
                    P[3 * n + 2] = z;
                    n++;
                }
    run_and_check(P, n, 0, n);
    free(P);
}

TEST(delaunay_cylinder_samples_with_and_without_fixed_point_images)
{
    /* a capped cylinder on a polar grid: cospherical rings; cos(pi/2) ~ 6e-17 has no
     * integer image at the set's scale, so the exact integer and the expansion stages
     * both decide parts of the same triangulation */
    size_t n = 0, i;
    double *P = malloc(3 * 2000 * sizeof *P);
    int a, b, m = 12;
    for (a = 0; a < 8; a++)
        for (b = 0; b < 2 * m; b++) {
            double ph = 3.14159265358979 * b / m;
            P[3 * n] = cos(ph), P[3 * n + 1] = sin(ph), P[3 * n + 2] = 2.0 * a / 7.0;
            n++;
        }
    for (a = 1; a < 4; a++)
        for (b = 0; b < 2 * m; b++) {
            double ph = 3.14159265358979 * b / m, r = a / 4.0;
            for (i = 0; i < 2; i++) {
                P[3 * n] = r * cos(ph), P[3 * n + 1] = r * sin(ph), P[3 * n + 2] = 2.0 * (double)i;
                n++;
            }
        }
    run_and_check(P, n, 0, n);
    free(P);
}

TEST(delaunay_cavities_of_hundreds_of_vertices_link_like_small_ones)
{
    /* the centre of a sampled sphere, inserted last (no_sort in run_and_check), conflicts
     * with every tet: its cavity has every point on its boundary */
    size_t n = 0;
    double *P = malloc(3 * 400 * sizeof *P);
    rng_state = 99;
    while (n < 300) {
        double x = 2 * urand() - 1, y = 2 * urand() - 1, z = 2 * urand() - 1;
        double r = sqrt(x * x + y * y + z * z);
        if (r < 0.1 || r > 1)
            continue;
        P[3 * n] = x / r, P[3 * n + 1] = y / r, P[3 * n + 2] = z / r;
        n++;
    }
    P[3 * n] = P[3 * n + 1] = P[3 * n + 2] = 0.0;
    n++;
    run_and_check(P, n, 0, n);
    free(P);
}

TEST(delaunay_duplicates_are_merged_and_reported)
{
    size_t n = 1500, i, base = 1000;
    double *P = malloc(3 * n * sizeof *P);
    svam_ctx ctx;
    test_alloc ta;
    svam_delaunay d;
    double hv, vol;
    rng_state = 99;
    for (i = 0; i < 3 * base; i++)
        P[i] = floor(urand() * 64) / 8; /* a coarse grid: degenerate as well */
    for (i = base; i < n; i++)
        memcpy(P + 3 * i, P + 3 * (size_t)((i * 7919) % base), 3 * sizeof *P);
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_delaunay3d(&ctx, P, n, NULL, &d), SVAM_OK);
    CHECK(d.nv + d.ndup == n);
    CHECK(d.ndup >= n - base);
    for (i = 0; i < n; i++) {
        CHECK(d.vmap[i] < d.nv);
        CHECK(memcmp(d.V + 3 * (size_t)d.vmap[i], P + 3 * i, 3 * sizeof *P) == 0);
    }
    for (i = 0; i + 1 < d.nv; i++) /* distinct vertices, numbered by first occurrence */
        CHECK(d.vmap[i] <= i);
    vol = check_delaunay(&d, 0, &hv);
    CHECK_NEAR(vol, hv, 1e-9 * hv);
    svam_delaunay_free(&ctx, &d);
    CHECK_NO_LEAKS(&ta);
    free(P);
}

TEST(delaunay_rejects_coplanar_and_too_few_points)
{
    double P[3 * 50];
    size_t i;
    svam_ctx ctx;
    test_alloc ta;
    svam_delaunay d;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 50; i++) {
        P[3 * i] = (double)(i % 7);
        P[3 * i + 1] = (double)(i / 7);
        P[3 * i + 2] = 2.0;
    }
    CHECK_STATUS(svam_delaunay3d(&ctx, P, 50, NULL, &d), SVAM_E_GEOMETRY);
    CHECK(strstr(ctx.message, "coplanar") != NULL);
    CHECK(d.T == NULL && d.nt == 0);
    CHECK_STATUS(svam_delaunay3d(&ctx, P, 3, NULL, &d), SVAM_E_GEOMETRY);
    P[4] = NAN;
    CHECK_STATUS(svam_delaunay3d(&ctx, P, 50, NULL, &d), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "point 1") != NULL);
    CHECK_NO_LEAKS(&ta);
}

TEST(delaunay_allocation_failures_leak_nothing)
{
    size_t n;
    double *P = lattice(4, &n);
    long k, total;
    svam_ctx ctx;
    test_alloc ta;
    svam_delaunay d;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_delaunay3d(&ctx, P, n, NULL, &d), SVAM_OK);
    svam_delaunay_free(&ctx, &d);
    total = ta.total_allocs;
    for (k = 1; k <= total; k++) {
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        CHECK_STATUS(svam_delaunay3d(&ctx, P, n, NULL, &d), SVAM_E_NOMEM);
        CHECK(d.T == NULL && d.V == NULL);
        CHECK_NO_LEAKS(&ta);
    }
    free(P);
}

/* The inlined filters of the Delaunay loop never contradict the exact predicates, on
 * random, nearly co-spherical (sphere samples, ulp-perturbed lattice points) and exactly
 * co-spherical inputs. */
TEST(delaunay_filters_agree_with_exact_predicates)
{
    long wrong_a = 0, wrong_dd = 0, wrong_o = 0, decided = 0, zeros_claimed = 0;
    int trial;
    rng_state = 4242;
    for (trial = 0; trial < 300000; trial++) {
        double p[5][3];
        int k, kind = trial % 4, ex, f;
        for (k = 0; k < 5; k++) {
            if (kind == 0) {
                p[k][0] = urand(); p[k][1] = urand(); p[k][2] = urand();
            } else if (kind == 1) {
                double th = 3.14159265358979 * urand(), ph = 6.28318530717959 * urand();
                double r = 1e-3;
                p[k][0] = 0.3 + r * sin(th) * cos(ph);
                p[k][1] = -0.7 + r * sin(th) * sin(ph);
                p[k][2] = 1.1 + r * cos(th);
            } else {
                static const int L[6][3] = {{3, 4, 0}, {0, 3, 4}, {4, 0, 3}, {-3, 4, 0}, {0, -5, 0}, {5, 0, 0}};
                int j = (int)(urand() * 6), m;
                for (m = 0; m < 3; m++)
                    p[k][m] = 0.125 * L[(j + k) % 6][m] + 7.0;
                if (kind == 3)
                    for (m = 0; m < 3; m++)
                        p[k][m] = nextafter(p[k][m], urand() < 0.5 ? 0.0 : 100.0);
            }
        }
        ex = svam_insphere_sign(p[0], p[1], p[2], p[3], p[4]);
        f = vor_insphere_filter(p[0], p[1], p[2], p[3], p[4]);
        if (f && f != ex)
            wrong_a++;
        f = vor_insphere_dd(p[0], p[1], p[2], p[3], p[4]);
        if (f && f != ex)
            wrong_dd++;
        if (f)
            decided++;
        if (ex == 0 && f)
            zeros_claimed++;
        ex = svam_orient3d_sign(p[0], p[1], p[2], p[3]);
        f = vor_orient3d_filter(p[0], p[1], p[2], p[3]);
        if (f && f != ex)
            wrong_o++;
    }
    CHECK_MSG(wrong_a == 0, "stage A insphere filter wrong %ld times", wrong_a);
    CHECK_MSG(wrong_dd == 0, "double-double insphere filter wrong %ld times", wrong_dd);
    CHECK_MSG(zeros_claimed == 0, "%ld exact zeros given a sign", zeros_claimed);
    CHECK_MSG(wrong_o == 0, "orient3d filter wrong %ld times", wrong_o);
    CHECK(decided > 150000);
}

TEST(delaunay_equals_tetgen_on_points_in_general_position)
{
    size_t n = 2000, i;
    double *P = malloc(3 * n * sizeof *P);
    svam_ctx ctx;
    test_alloc ta;
    svam_delaunay d;
    svam_tetmesh tm;
    rng_state = 777;
    for (i = 0; i < 3 * n; i++)
        P[i] = urand() * 10.0 - 3.0;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(svam_delaunay3d(&ctx, P, n, NULL, &d), SVAM_OK);
    memset(&tm, 0, sizeof tm);
    if (!svam_tet_available()) {
        CHECK_STATUS(svam_tet_delaunay(&ctx, P, n, &tm), SVAM_E_UNSUPPORTED);
    } else {
        CHECK_MSG(svam_tet_delaunay(&ctx, P, n, &tm) == SVAM_OK, "%s", ctx.message);
        CHECK_MSG(tm.nt == d.nt, "tetgen %zu tets, svam %zu", tm.nt, d.nt);
        CHECK(tm.nv >= n);
        if (tm.nt == d.nt && tm.nv >= n) {
            uint32_t *a = canonical_tets(d.T, d.nt), *b = canonical_tets(tm.T, tm.nt);
            /* no duplicates: vertex ids are input indices in both */
            CHECK(memcmp(a, b, 4 * d.nt * sizeof *a) == 0);
            free(a);
            free(b);
        }
    }
    svam_tetmesh_free(&ctx, &tm);
    svam_delaunay_free(&ctx, &d);
    CHECK_NO_LEAKS(&ta);
    free(P);
}

#include "test_cells.inc"

static const test_case cases[] = {
    T(delaunay_random_points_are_valid_and_fill_their_hull),
    T(delaunay_empty_sphere_on_grid_points),
    T(delaunay_box_face_samples_have_no_flat_tets),
    T(delaunay_cospherical_cube_corners_and_sphere_lattice),
    T(delaunay_cylinder_samples_with_and_without_fixed_point_images),
    T(delaunay_cavities_of_hundreds_of_vertices_link_like_small_ones),
    T(delaunay_duplicates_are_merged_and_reported),
    T(delaunay_rejects_coplanar_and_too_few_points),
    T(delaunay_allocation_failures_leak_nothing),
    T(delaunay_filters_agree_with_exact_predicates),
    T(delaunay_equals_tetgen_on_points_in_general_position),
    CELL_CASES,
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
