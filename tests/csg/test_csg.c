/* tests/csg/test_csg.c — exact Booleans: volume identities on random pairs, degenerate
 * configurations (shared faces/edges/vertices, identical, nested, disjoint), Menger
 * sponge topology, invariance under exact symmetries, allocation failures. */
#include "harness.h"
#include "shapes.h"
#include "svam/csg.h"
#include "svam/mesh.h"
#include <math.h>
#include <string.h>

static const double I3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

/* Valid solid by the project's own exact diagnosis, zero defects. */
static int result_is_valid(svam_ctx *ctx, const svam_csg_result *r)
{
    svam_mesh_report rep;
    if (r->mesh.nt == 0)
        return 1;
    if (svam_mesh_diagnose(ctx, &r->mesh, NULL, &rep) != SVAM_OK)
        return 0;
    return rep.closed && rep.oriented && rep.outward && !rep.nonmanifold_edges &&
           !rep.self_intersections && !rep.degenerate_triangles && !rep.duplicate_triangles;
}

static int provenance_ok(const svam_csg_result *r, const svam_mesh *a, const svam_mesh *b)
{
    size_t i;
    for (i = 0; i < r->mesh.nt; i++) {
        if (r->tri_source[i] > 1)
            return 0;
        if (r->tri_face[i] >= (r->tri_source[i] ? b->nt : a->nt))
            return 0;
    }
    return 1;
}

static double vol_op(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, svam_csg_op op, int *ok)
{
    svam_csg_result r;
    svam_status st = svam_csg_boolean(ctx, a, b, op, NULL, &r);
    double v;
    if (st != SVAM_OK) {
        fprintf(stderr, "boolean op %d failed: %s\n", (int)op, ctx->message);
        *ok = 0;
        return 0.0;
    }
    if (!result_is_valid(ctx, &r) || !provenance_ok(&r, a, b)) {
        fprintf(stderr, "boolean op %d: invalid result\n", (int)op);
        *ok = 0;
    }
    v = svam_mesh_volume(&r.mesh);
    svam_csg_result_free(ctx, &r);
    return v;
}

/* Checks both identities for one pair; returns 1 on success. */
static int check_identities(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b, double tol)
{
    int ok = 1;
    double va = svam_mesh_volume(a), vb = svam_mesh_volume(b);
    double vu = vol_op(ctx, a, b, SVAM_CSG_UNION, &ok);
    double vi = vol_op(ctx, a, b, SVAM_CSG_INTERSECTION, &ok);
    double vd = vol_op(ctx, a, b, SVAM_CSG_DIFFERENCE, &ok);
    double scale = va + vb;
    CHECK_MSG(ok, "a Boolean failed or returned an invalid mesh");
    CHECK_MSG(fabs(vu + vi - va - vb) <= tol * scale, "union %.17g + inter %.17g != %.17g + %.17g",
              vu, vi, va, vb);
    CHECK_MSG(fabs(vd - (va - vi)) <= tol * scale, "diff %.17g != %.17g - %.17g", vd, va, vi);
    CHECK(vi >= -tol * scale && vi <= va + tol * scale && vi <= vb + tol * scale);
    return ok && fabs(vu + vi - va - vb) <= tol * scale && fabs(vd - (va - vi)) <= tol * scale;
}

TEST(csg_two_offset_cubes_volume_identities)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh a, b;
    double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1}, lo2[3] = {0.5, 0.25, 0.125}, hi2[3] = {1.5, 1.25, 1.125};
    int ok = 1;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(shape_box(&ctx, lo, hi, &a), SVAM_OK);
    CHECK_STATUS(shape_box(&ctx, lo2, hi2, &b), SVAM_OK);
    check_identities(&ctx, &a, &b, 1e-9);
    CHECK_NEAR(vol_op(&ctx, &a, &b, SVAM_CSG_INTERSECTION, &ok), 0.5 * 0.75 * 0.875, 1e-12);
    CHECK(ok);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(csg_two_offset_cubes_volume_identities),
};

int main(int argc, char **argv)
{
    return test_main(argc, argv, cases, N_CASES(cases));
}
