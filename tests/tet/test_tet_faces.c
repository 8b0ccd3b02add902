/* tests/tet/test_tet_faces.c — the conversion of TetGen's face list: faces oriented out
 * of the domain, and the repair of a face pair that a late flip of TetGen left stale. */
#include "harness.h"
#include "tet/internal.h"

#include <string.h>

/* A square pyramid split along the diagonal 0-2 of its base: tets (0,1,2,4), (0,2,3,4).
 * The base quad 0,1,2,3 (z = 0) is the facet. */
static void pyramid(svam_ctx *ctx, svam__tg_raw *r, const int32_t base_faces[6])
{
    static const double V[15] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0.5, 0.5, 1};
    static const int32_t T[8] = {0, 1, 2, 4, 0, 2, 3, 4};
    memset(r, 0, sizeof *r);
    r->nv = 5, r->nt = 2, r->nf = 2;
    if (svam__tg_raw_alloc(ctx, r, 0, 0, 1) != SVAM_OK)
        return;
    memcpy(r->V, V, sizeof V);
    memcpy(r->T, T, sizeof T);
    memcpy(r->F, base_faces, 6 * sizeof *r->F);
    r->fmarker[0] = r->fmarker[1] = 7;
}

static int same_set(const int32_t *f, int a, int b, int c)
{
    int k, n = 0;
    for (k = 0; k < 3; k++)
        n += f[k] == a || f[k] == b || f[k] == c;
    return n == 3;
}

/* The listed base faces use the other diagonal (1-3): they are swapped for the tets'
 * faces on diagonal 0-2, and both are oriented out of the domain (downwards). */
TEST(tet_faces_stale_flipped_pair_is_replaced_by_the_tets_faces)
{
    svam_ctx ctx;
    test_alloc ta;
    svam__tg_raw r;
    static const int32_t stale[6] = {0, 1, 3, 1, 2, 3};
    int32_t region[2] = {0, 0};
    int i;
    test_ctx_init(&ctx, &ta);
    pyramid(&ctx, &r, stale);
    CHECK(r.F != NULL);
    CHECK_STATUS(svam__tet_orient_faces(&ctx, &r, region, NULL), SVAM_OK);
    CHECK(same_set(r.F, 0, 1, 2) || same_set(r.F, 0, 2, 3));
    CHECK(same_set(r.F + 3, 0, 1, 2) || same_set(r.F + 3, 0, 2, 3));
    CHECK(!same_set(r.F, 0, 1, 2) || !same_set(r.F + 3, 0, 1, 2));
    CHECK(r.fmarker[0] == 7 && r.fmarker[1] == 7);
    for (i = 0; i < 2; i++) { /* outward = downward normal: z of (b-a)×(c-a) < 0 */
        const double *a = r.V + 3 * r.F[3 * i], *b = r.V + 3 * r.F[3 * i + 1];
        const double *c = r.V + 3 * r.F[3 * i + 2];
        double nz = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        CHECK_MSG(nz < 0, "face %d normal z %g", i, nz);
    }
    svam__tg_raw_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
}

/* A listed face that no tet has, with no partner to flip with, is an error. */
TEST(tet_faces_a_face_of_no_tet_is_an_internal_error)
{
    svam_ctx ctx;
    test_alloc ta;
    svam__tg_raw r;
    static const int32_t bad[6] = {0, 1, 2, 1, 3, 4}; /* (1,3,4) is no tet's face */
    int32_t region[2] = {0, 0};
    double where[3] = {-1, -1, -1};
    test_ctx_init(&ctx, &ta);
    pyramid(&ctx, &r, bad);
    CHECK(r.F != NULL);
    CHECK_STATUS(svam__tet_orient_faces(&ctx, &r, region, where), SVAM_E_INTERNAL);
    CHECK(strstr(ctx.message, "faces that belong to no tet (1 of 2") != NULL);
    /* it says where: the centroid of (1,3,4), on the facet of marker 7 */
    CHECK_NEAR(where[0], 0.5, 1e-15);
    CHECK_NEAR(where[1], 0.5, 1e-15);
    CHECK_NEAR(where[2], 1.0 / 3.0, 1e-15);
    CHECK_MSG(strstr(ctx.message, "the first near (0.5, 0.5, 0.333333), facet marker 7") != NULL,
              "%s", ctx.message);
    svam__tg_raw_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(tet_faces_stale_flipped_pair_is_replaced_by_the_tets_faces),
    T(tet_faces_a_face_of_no_tet_is_an_internal_error),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
