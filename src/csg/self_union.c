/* csg/self_union.c — the solid a closed mesh encloses, as one valid solid: overlapping
 * shells united (classes of shells that do not cross each other, united in turn by the
 * exact Boolean) and shells crossing themselves resolved (the Boolean of those shells
 * with themselves: every triangle is cut by every triangle crossing it, and the fragments
 * on the boundary of {winding number > 0} are kept).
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

/* ---- classes of shells -------------------------------------------------------------
 * The Boolean of two meshes cuts the triangles of one by those of the other. So the
 * shells are split into classes whose shells do not cross each other (a greedy colouring
 * of the graph of crossing shells, in shell order), and the classes are united one after
 * the other: every crossing is then between two operands. Shells crossing themselves go
 * into one class united with itself first (the Boolean of a mesh with itself cuts every
 * triangle by every triangle crossing it). Usually two classes: one Boolean. */

typedef struct shell_classes {
    uint32_t *cls;       /* #nshells class of each shell; SELF for self-crossing ones */
    uint32_t nclasses;   /* classes 0..nclasses-1 (besides SELF) */
    int has_self;
} shell_classes;

#define SELF UINT32_MAX

static svam_status classify_shells(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                                   shell_classes *sc)
{
    svam_mesh_report r;
    svam__vec pairs;
    uint32_t *off = NULL, *adj = NULL, *used = NULL;
    size_t i, np, s;
    svam_status st;
    svam__vec_init(&pairs, 2 * sizeof(uint32_t));
    memset(sc, 0, sizeof *sc);
    st = svam__mesh_diagnose_listing(ctx, m, &r, &pairs);
    np = pairs.len;
    sc->cls = (uint32_t *)svam__calloc(ctx, tp->nshells + 1, sizeof *sc->cls);
    off = (uint32_t *)svam__calloc(ctx, tp->nshells + 2, sizeof *off);
    adj = (uint32_t *)svam__malloc_array(ctx, 2 * np + 1, sizeof *adj);
    used = (uint32_t *)svam__malloc_array(ctx, tp->nshells + 1, sizeof *used);
    if (!st && (!sc->cls || !off || !adj || !used))
        st = svam__nomem(ctx, "self-union");
    for (i = 0; !st && i < np; i++) { /* adjacency of shells (CSR, with repeats) */
        const uint32_t *p = (const uint32_t *)pairs.data + 2 * i;
        uint32_t a = tp->shell[p[0]], b = tp->shell[p[1]];
        if (a == b)
            sc->cls[a] = SELF;
        else
            off[a + 2]++, off[b + 2]++;
    }
    for (s = 0; !st && s < tp->nshells; s++)
        off[s + 2] += off[s + 1];
    for (i = 0; !st && i < np; i++) {
        const uint32_t *p = (const uint32_t *)pairs.data + 2 * i;
        uint32_t a = tp->shell[p[0]], b = tp->shell[p[1]];
        if (a != b) {
            adj[off[a + 1]++] = b;
            adj[off[b + 1]++] = a;
        }
    }
    for (s = 0; !st && s < tp->nshells; s++)
        used[s] = SELF;
    for (s = 0; !st && s < tp->nshells; s++) { /* smallest class no crossing shell has */
        uint32_t c = 0, j;
        if (sc->cls[s] == SELF) {
            sc->has_self = 1;
            continue;
        }
        for (j = off[s]; j < off[s + 1]; j++)
            if (adj[j] < s && sc->cls[adj[j]] != SELF)
                used[sc->cls[adj[j]]] = (uint32_t)s;
        while (used[c] == s)
            c++;
        sc->cls[s] = c;
        if (c + 1 > sc->nclasses)
            sc->nclasses = c + 1;
    }
    svam__free(ctx, off);
    svam__free(ctx, adj);
    svam__free(ctx, used);
    svam__vec_free(ctx, &pairs);
    if (st) {
        svam__free(ctx, sc->cls);
        sc->cls = NULL;
    }
    return st;
}

/* the triangles of m whose shell is in class c, over m's vertex array (not copied) */
static svam_status class_mesh(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                              const shell_classes *sc, uint32_t c, svam_mesh *out)
{
    size_t t, n = 0;
    out->V = m->V;
    out->nv = m->nv;
    out->T = (uint32_t *)svam__malloc_array(ctx, m->nt + 1, 3 * sizeof *out->T);
    if (!out->T)
        return svam__nomem(ctx, "self-union");
    for (t = 0; t < m->nt; t++)
        if (tp->shell[t] != SVAM_NONE && sc->cls[tp->shell[t]] == c)
            memcpy(out->T + 3 * n++, m->T + 3 * t, 3 * sizeof *out->T);
    out->nt = n;
    return SVAM_OK;
}

/* acc ∪= (class mesh a, or a ∪ a when self): acc->mesh.nt == 0 means empty so far */
static svam_status unite_into(svam_ctx *ctx, svam_csg_result *acc, const svam_mesh *a,
                              int self, const svam_csg_options *o)
{
    svam_csg_result r;
    svam_status st;
    if (a->nt == 0)
        return SVAM_OK;
    if (self || acc->mesh.nt > 0) {
        st = svam_csg_boolean(ctx, self ? a : &acc->mesh, a, SVAM_CSG_UNION, o, &r);
        if (st)
            return st;
        if (self && acc->mesh.nt > 0) { /* then with what came before */
            svam_csg_result r2;
            st = svam_csg_boolean(ctx, &acc->mesh, &r.mesh, SVAM_CSG_UNION, o, &r2);
            svam_csg_result_free(ctx, &r);
            if (st)
                return st;
            r = r2;
        }
        svam_csg_result_free(ctx, acc);
        *acc = r;
        return SVAM_OK;
    }
    /* the first class as it is: its shells cross nothing of their own class */
    st = svam_mesh_copy(ctx, a, &acc->mesh);
    return st ? svam__nomem(ctx, "self-union") : SVAM_OK;
}

static svam_status unite_classes(svam_ctx *ctx, const svam_mesh *m, const svam_csg_options *o,
                                 svam_csg_result *res)
{
    svam__topo tp;
    shell_classes sc;
    svam_mesh part;
    uint32_t c;
    svam_status st = svam__topo_build(ctx, m, &tp);
    memset(&sc, 0, sizeof sc);
    memset(&part, 0, sizeof part);
    if (!st)
        st = classify_shells(ctx, m, &tp, &sc);
    for (c = 0; !st && c < sc.nclasses; c++) {
        st = class_mesh(ctx, m, &tp, &sc, c, &part);
        if (!st)
            st = unite_into(ctx, res, &part, 0, o);
        svam__free(ctx, part.T);
        part.T = NULL;
    }
    if (!st && sc.has_self) {
        st = class_mesh(ctx, m, &tp, &sc, SELF, &part);
        if (!st)
            st = unite_into(ctx, res, &part, 1, o);
        svam__free(ctx, part.T);
    }
    if (!st && sc.nclasses + (sc.has_self ? 1u : 0u) < 2 && !sc.has_self) {
        /* one class of non-crossing shells that is still not a solid (touching shells):
           the Boolean with itself merges what touches */
        svam_csg_result r;
        st = svam_csg_boolean(ctx, m, m, SVAM_CSG_UNION, o, &r);
        if (!st) {
            svam_csg_result_free(ctx, res);
            *res = r;
        }
    }
    svam__free(ctx, sc.cls);
    svam__topo_free(ctx, &tp);
    if (st)
        svam_csg_result_free(ctx, res);
    return st;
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
    st = unite_classes(ctx, m, &o, &res);
    if (st != SVAM_OK)
        return svam__prefix(ctx, st, "self-union");
    if (res.mesh.nt == 0) {
        svam_csg_result_free(ctx, &res);
        return svam__fail(ctx, SVAM_E_BAD_MESH, "self-union: the mesh encloses no volume "
                          "(winding number nowhere positive)");
    }
    st = svam_mesh_diagnose(ctx, &res.mesh, NULL, &after);
    if (st == SVAM_OK && !svam_mesh_report_is_solid(&after) && after.nonmanifold_vertices &&
        !after.nonmanifold_edges) {
        /* the solid touches itself at points (the Boolean keeps a copy of such a vertex
           per sheet, at one position): each sheet but one gets a vertex of its own */
        st = svam_mesh_separate_touching_sheets(ctx, &res.mesh, 1, NULL);
        if (st == SVAM_OK)
            st = svam_mesh_diagnose(ctx, &res.mesh, NULL, &after);
        else if (st == SVAM_E_GEOMETRY)
            st = SVAM_OK; /* reported below from the diagnosis */
    }
    if (st == SVAM_OK && !svam_mesh_report_is_solid(&after)) {
        char text[SVAM_MESSAGE_SIZE];
        svam_mesh_report_describe(&after, text, sizeof text);
        st = svam__fail(ctx, after.nonmanifold_edges || after.nonmanifold_vertices
                                 ? SVAM_E_BAD_MESH : SVAM_E_INTERNAL,
                        "self-union: the united solid %s: %s%s",
                        after.nonmanifold_edges || after.nonmanifold_vertices
                            ? "touches itself along an edge or at a point, which no closed "
                              "2-manifold can (move the parts apart or merge them)"
                            : "failed its check",
                        text, after.nonmanifold_edges || after.nonmanifold_vertices
                                  ? "" : " (please report this input)");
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
