/* tests/geom/repair_util.c — see repair_util.h. */
#include "repair_util.h"
#include "harness.h"
#include <stdlib.h>
#include <string.h>

svam_mesh_report diagnose_ok(const svam_mesh *m)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh_report r;
    test_ctx_init(&ctx, &ta);
    CHECK_MSG(svam_mesh_diagnose(&ctx, m, NULL, &r) == SVAM_OK, "%s", ctx.message);
    CHECK_NO_LEAKS(&ta);
    return r;
}

svam_mesh repair_ok(const svam_mesh *m, unsigned flags, double tol, size_t max_hole,
                    svam_repair_report *rr)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_repair_options o;
    svam_mesh out, copy;
    test_ctx_init(&ctx, &ta);
    svam_repair_options_init(&o);
    o.flags = flags;
    o.weld_tolerance = tol;
    if (max_hole)
        o.max_hole_edges = max_hole;
    memset(&out, 0, sizeof out);
    CHECK_MSG(svam_mesh_repair(&ctx, m, &o, &out, rr) == SVAM_OK, "%s", ctx.message);
    /* hand the arrays over to malloc ownership so the caller can free them plainly */
    copy.nv = out.nv;
    copy.nt = out.nt;
    copy.V = (double *)malloc(3 * out.nv * sizeof(double) + 1);
    copy.T = (uint32_t *)malloc(3 * out.nt * sizeof(uint32_t) + 1);
    if (out.nv)
        memcpy(copy.V, out.V, 3 * out.nv * sizeof(double));
    if (out.nt)
        memcpy(copy.T, out.T, 3 * out.nt * sizeof(uint32_t));
    svam_mesh_free(&ctx, &out);
    CHECK_NO_LEAKS(&ta);
    return copy;
}

void free_plain(svam_mesh *m)
{
    free(m->V);
    free(m->T);
    memset(m, 0, sizeof *m);
}

void repair_survives_allocation_failures(const svam_mesh *m, const svam_repair_options *o,
                                         const svam_repair_report *ref, long max_k)
{
    svam_repair_report rr;
    long k;
    int reached_ok = 0;
    for (k = 1; k < max_k && !reached_ok; k++) {
        svam_ctx ctx;
        test_alloc ta;
        svam_mesh out;
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_mesh_repair(&ctx, m, o, &out, &rr);
        if (st == SVAM_OK) {
            reached_ok = 1;
            CHECK(memcmp(&rr, ref, sizeof rr) == 0);
            svam_mesh_free(&ctx, &out);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(out.V == NULL && out.T == NULL && rr.struct_size == 0);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK_MSG(reached_ok, "no run succeeded within %ld allocations", max_k);
}
