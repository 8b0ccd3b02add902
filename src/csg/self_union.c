/* csg/self_union.c — the solid a closed mesh encloses, as one valid solid: overlapping
 * shells united and a shell crossing itself resolved, by the exact Boolean of the mesh
 * with itself (every triangle is then cut by every triangle that crosses it, and the
 * fragments on the boundary of {winding number > 0} are kept).
 * Based on: the winding-number interior of self-intersecting solids (Zhou, Grinspun,
 * Zorin & Jacobson, "Mesh arrangements for solid geometry", 2016); the plane-based exact
 * Boolean of csg.c (Campen & Kobbelt 2010). */
#include "geom/internal.h"
#include "svam/csg.h"
#include "svam/mesh.h"

void svam_csg_union_report_init(svam_csg_union_report *rep)
{
    memset(rep, 0, sizeof *rep);
    rep->struct_size = sizeof *rep;
}

static svam_status copy_mesh(svam_ctx *ctx, const svam_mesh *m, svam_mesh *out)
{
    svam_status st = svam_mesh_copy(ctx, m, out);
    if (st != SVAM_OK) {
        memset(out, 0, sizeof *out);
        return svam__nomem(ctx, "self-union");
    }
    return SVAM_OK;
}

/* why the Boolean cannot take m: it must be closed with every edge used as often each
 * way (a shell may cross or touch others) */
static svam_status refuse(svam_ctx *ctx, const svam_mesh_report *r)
{
    char text[SVAM_MESSAGE_SIZE];
    svam_mesh_report_describe(r, text, sizeof text);
    return svam__fail(ctx, SVAM_E_BAD_MESH, "self-union needs a closed, consistently oriented "
                      "mesh (repair it first): %s", text);
}

svam_status svam_csg_self_union(svam_ctx *ctx, const svam_mesh *m, const svam_csg_options *opt,
                                svam_mesh *out, svam_csg_union_report *rep)
{
    svam_csg_union_report r;
    svam_mesh_report before, after;
    svam_csg_result res;
    svam_csg_options o;
    svam_status st;
    if (out)
        memset(out, 0, sizeof *out);
    if (rep)
        memset(rep, 0, sizeof *rep);
    if (!ctx || !m || !out)
        return ctx ? svam__fail(ctx, SVAM_E_INVALID_ARG, "self-union: NULL argument")
                   : SVAM_E_INVALID_ARG;
    svam_csg_union_report_init(&r);
    st = svam_mesh_diagnose(ctx, m, NULL, &before);
    if (st != SVAM_OK)
        return st;
    r.shells_before = r.shells_after = before.shells;
    r.crossing_pairs = before.self_intersections;
    r.volume_before = r.volume_after = before.volume;
    if (svam_mesh_report_is_solid(&before)) { /* nothing to unite */
        st = copy_mesh(ctx, m, out);
        if (st == SVAM_OK && rep)
            *rep = r;
        return st;
    }
    if (!before.closed || before.misoriented_edges || before.degenerate_triangles)
        return refuse(ctx, &before);
    if (opt)
        o = *opt;
    else
        svam_csg_options_init(&o);
    o.check_inputs = 1;
    memset(&res, 0, sizeof res);
    st = svam_csg_boolean(ctx, m, m, SVAM_CSG_UNION, &o, &res);
    if (st != SVAM_OK)
        return svam__prefix(ctx, st, "self-union");
    if (res.mesh.nt == 0) {
        svam_csg_result_free(ctx, &res);
        return svam__fail(ctx, SVAM_E_BAD_MESH, "self-union: the mesh encloses no volume "
                          "(winding number nowhere positive)");
    }
    st = svam_mesh_diagnose(ctx, &res.mesh, NULL, &after);
    if (st == SVAM_OK && !svam_mesh_report_is_solid(&after)) {
        char text[SVAM_MESSAGE_SIZE];
        svam_mesh_report_describe(&after, text, sizeof text);
        st = svam__fail(ctx, SVAM_E_INTERNAL, "self-union: the united mesh failed its check: "
                        "%s (please report this input)", text);
    }
    if (st != SVAM_OK) {
        svam_csg_result_free(ctx, &res);
        return st;
    }
    r.united = 1;
    r.shells_after = after.shells;
    r.volume_after = after.volume;
    r.grid_step_used = res.grid_step_used;
    *out = res.mesh; /* the provenance arrays are not needed */
    res.mesh.V = NULL;
    res.mesh.T = NULL;
    res.mesh.nv = res.mesh.nt = 0;
    svam_csg_result_free(ctx, &res);
    svam__log(ctx, 0, "self-union: %zu shells with %zu crossing triangle pairs -> %zu shells, "
              "volume %.6g -> %.6g (grid step %g)", r.shells_before, r.crossing_pairs,
              r.shells_after, r.volume_before, r.volume_after, r.grid_step_used);
    if (rep)
        *rep = r;
    return SVAM_OK;
}
