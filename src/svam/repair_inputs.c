/* svam/repair_inputs.c — `svam generate --repair LIST`: the components that are not valid
 * solids are repaired before validation (the mesh repairs of svam/mesh.h, then the exact
 * self-union of svam/csg.h for overlapping or self-crossing shells), and the report says
 * what was done to each. Based on: the repairs of geom/repair*.c and csg/self_union.c. */
#include "repair_inputs.h"
#include "core/internal.h"
#include "internal.h"
#include "svam/csg.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

void svam__repaired_free(svam_ctx *ctx, svam__repaired *r)
{
    size_t i;
    for (i = 0; r->meshes && i < r->n; i++)
        svam_mesh_free(ctx, &r->meshes[i]);
    svam__free(ctx, r->meshes);
    svam__free(ctx, r->inputs);
    memset(r, 0, sizeof *r);
}

/* The exact self-union snaps its input to a grid, and where surfaces overlapped it leaves
 * features at that scale: vertices a grid step apart, triangles a grid step high, pairs
 * folded flat onto each other. A valid solid, but TetGen (whose tolerances are relative)
 * crashes on them (measured: the corpus' 0805 resistor). They are welded, flipped and
 * collapsed at UNION_CLEAN_STEPS grid steps; the result is kept when it is still a valid
 * solid and something changed. */
#define UNION_CLEAN_STEPS 2.0

typedef struct xkey {
    double x;
    uint32_t v;
} xkey;

static int xkey_cmp(const void *a, const void *b)
{
    const xkey *p = (const xkey *)a, *q = (const xkey *)b;
    return p->x < q->x ? -1 : p->x > q->x ? 1 : (p->v > q->v) - (p->v < q->v);
}

/* do vertices u and v share an edge of m? */
static int joined(const svam_mesh *m, uint32_t u, uint32_t v)
{
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *f = m->T + 3 * t;
        if ((f[0] == u || f[1] == u || f[2] == u) && (f[0] == v || f[1] == v || f[2] == v))
            return 1;
    }
    return 0;
}

/* The closest two vertices of m closer than tol that share no edge (sheets the union
 * left all but touching), by a sweep along x: *found = 0 when there are none. The edge
 * test is a scan of the triangles, made for at most MAX_NEAR_PAIRS candidates. */
#define MAX_NEAR_PAIRS 256
static svam_status near_sheets(svam_ctx *ctx, const svam_mesh *m, double tol, int *found,
                               uint32_t *a, uint32_t *b, double *dist)
{
    xkey *k = (xkey *)svam__malloc_array(ctx, m->nv + 1, sizeof *k);
    size_t i, j, tried = 0;
    *found = 0;
    if (!k)
        return svam__nomem(ctx, "component repair");
    for (i = 0; i < m->nv; i++)
        k[i].x = m->V[3 * i], k[i].v = (uint32_t)i;
    qsort(k, m->nv, sizeof *k, xkey_cmp);
    for (i = 0; i < m->nv && tried < MAX_NEAR_PAIRS; i++)
        for (j = i + 1; j < m->nv && k[j].x - k[i].x < tol && tried < MAX_NEAR_PAIRS; j++) {
            const double *p = m->V + 3 * (size_t)k[i].v, *q = m->V + 3 * (size_t)k[j].v;
            double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                            (p[2] - q[2]) * (p[2] - q[2]));
            if (!(d < tol) || (*found && d >= *dist))
                continue;
            tried++;
            if (joined(m, k[i].v, k[j].v))
                continue;
            *found = 1, *a = k[i].v, *b = k[j].v, *dist = d;
        }
    svam__free(ctx, k);
    return SVAM_OK;
}

static svam_status clean_union(svam_ctx *ctx, svam_mesh *m, double grid_step, char *line,
                               size_t size)
{
    svam_repair_options ro;
    svam_repair_report rr;
    svam_mesh_report r;
    svam_mesh out;
    svam_status st;
    size_t n;
    int found = 0;
    uint32_t a = 0, b = 0;
    double d = 0;
    if (!(grid_step > 0))
        return SVAM_OK;
    svam_repair_options_init(&ro);
    ro.flags = SVAM_REPAIR_WELD | SVAM_REPAIR_WELD_NEAR | SVAM_REPAIR_DEGENERATE |
               SVAM_REPAIR_DUPLICATES | SVAM_REPAIR_UNREFERENCED;
    ro.weld_tolerance = UNION_CLEAN_STEPS * grid_step;
    ro.flat_tolerance = UNION_CLEAN_STEPS * grid_step;
    st = svam_mesh_repair(ctx, m, &ro, &out, &rr);
    if (st && st != SVAM_E_BAD_MESH)
        return st;
    if (!st) {
        n = rr.vertices_welded_near + rr.degenerate_flipped + rr.degenerate_collapsed +
            rr.degenerate_removed + rr.duplicates_removed;
        st = n ? svam_mesh_diagnose(ctx, &out, NULL, &r) : SVAM_OK;
        if (!st && n && svam_mesh_report_is_solid(&r)) {
            size_t k = strlen(line);
            svam_mesh_free(ctx, m);
            *m = out;
            snprintf(line + k, size - k, "; at the union's grid scale: ");
            k = strlen(line);
            svam_repair_report_describe(&rr, line + k, size - k);
            return SVAM_OK;
        }
        svam_mesh_free(ctx, &out);
        if (st)
            return st;
    }
    /* the cleanup could not be kept (a weld refused, or one that pinches the surface):
       sheets closer than the grid scale are what TetGen crashes on (measured) */
    st = near_sheets(ctx, m, UNION_CLEAN_STEPS * grid_step, &found, &a, &b, &d);
    if (!st && found)
        st = svam__fail(ctx, SVAM_E_BAD_MESH, "the self-union's result has two sheets %.3g mm "
                        "apart (vertices %lu and %lu, within %g grid steps of %.3g mm: the "
                        "model's overlapping parts meet at a hair), which TetGen cannot mesh; "
                        "separate or fuse those parts in the model", d, (unsigned long)a + 1,
                        (unsigned long)b + 1, UNION_CLEAN_STEPS, grid_step);
    return st;
}

/* repair one mesh into *out; what was done into line (the repairs) and uline (the union,
 * "" when it did not run) */
static svam_status repair_one(svam_ctx *ctx, const svam_mesh *m, const svam_options *o,
                              svam_mesh *out, char *line, size_t size, char *uline,
                              size_t usize)
{
    svam_repair_options ro;
    svam_repair_report rr;
    svam_csg_union_report ur;
    svam_mesh_report r;
    svam_status st;
    uline[0] = '\0';
    svam_repair_options_init(&ro);
    ro.flags = o->repair & ~(unsigned)SVAM_REPAIR_UNION;
    ro.flags |= o->repair & SVAM_REPAIR_UNION ? SVAM_REPAIR_UNION | SVAM_REPAIR_OUTWARD : 0u;
    ro.weld_tolerance = o->repair_weld_tolerance;
    if (o->repair_max_hole_edges)
        ro.max_hole_edges = o->repair_max_hole_edges;
    st = svam_mesh_repair(ctx, m, &ro, out, &rr);
    if (st)
        return st;
    svam_repair_report_describe(&rr, line, size);
    st = svam_mesh_diagnose(ctx, out, NULL, &r);
    if (!st && (o->repair & SVAM_REPAIR_UNION) && r.closed && !r.misoriented_edges &&
        !svam_mesh_report_is_solid(&r)) {
        svam_csg_options co;
        svam_mesh united;
        svam_csg_options_init(&co);
        st = svam_csg_self_union(ctx, out, &co, &united, &ur);
        svam_mesh_free(ctx, out);
        *out = united;
        if (!st)
            snprintf(uline, usize, "united %lu shells (%lu crossing pairs) into %lu, volume %.6g "
                     "-> %.6g", (unsigned long)ur.shells_before,
                     (unsigned long)ur.crossing_pairs, (unsigned long)ur.shells_after,
                     ur.volume_before, ur.volume_after);
        if (!st)
            st = clean_union(ctx, out, ur.grid_step_used, uline, usize);
        if (!st)
            st = svam_mesh_diagnose(ctx, out, NULL, &r);
    }
    if (!st && !svam_mesh_report_is_solid(&r)) {
        char text[SVAM_MESSAGE_SIZE];
        svam_mesh_report_describe(&r, text, sizeof text);
        st = svam__fail(ctx, SVAM_E_BAD_MESH, "still not a valid solid after the repairs "
                        "(%s): %s%s", line, text,
                        rr.largest_hole_left ? " (a hole larger than the hole limit)" : "");
    }
    if (st)
        svam_mesh_free(ctx, out);
    return st;
}

/* A valid solid can still hold triangles that are flat up to rounding (collinear to 1e-8
 * of their size, which TetGen's tolerance takes as degenerate facets and crashes on) or
 * pairs folded flat onto each other: with the degenerate repair asked, they are flipped
 * or collapsed away (svam_mesh_repair, SVAM_REPAIR_DEGENERATE) and the result is used
 * when that changed something and it is still a valid solid. *changed = 0 leaves *out
 * empty. */
static svam_status flatten_solid(svam_ctx *ctx, const svam_mesh *m, svam_mesh *out,
                                 int *changed, char *line, size_t size)
{
    svam_repair_options ro;
    svam_repair_report rr;
    svam_mesh_report r;
    svam_status st;
    *changed = 0;
    svam_repair_options_init(&ro);
    ro.flags = SVAM_REPAIR_WELD | SVAM_REPAIR_DEGENERATE;
    st = svam_mesh_repair(ctx, m, &ro, out, &rr);
    if (st)
        return st;
    if (rr.degenerate_flipped + rr.degenerate_collapsed + rr.degenerate_removed) {
        st = svam_mesh_diagnose(ctx, out, NULL, &r);
        *changed = !st && svam_mesh_report_is_solid(&r);
    }
    if (*changed)
        svam_repair_report_describe(&rr, line, size);
    else
        svam_mesh_free(ctx, out);
    return st;
}

svam_status svam__repair_inputs(svam_ctx *ctx, const svam_input *comps, size_t n,
                                const svam_options *o, svam_report *rep, svam__repaired *out)
{
    size_t i, repaired = 0;
    svam_status st = SVAM_OK;
    memset(out, 0, sizeof *out);
    if (!o->repair || !comps || n == 0)
        return SVAM_OK;
    out->inputs = (svam_input *)svam__malloc_array(ctx, n, sizeof *out->inputs);
    out->meshes = (svam_mesh *)svam__calloc(ctx, n, sizeof *out->meshes);
    out->n = n;
    if (!out->inputs || !out->meshes) {
        svam__repaired_free(ctx, out);
        return svam__nomem(ctx, "component repair");
    }
    for (i = 0; i < n && !st; i++) {
        svam_mesh_report r;
        char what[160], line[400], uline[160];
        out->inputs[i] = comps[i];
        if (!comps[i].mesh)
            continue; /* validation names it */
        st = svam_mesh_diagnose(ctx, comps[i].mesh, NULL, &r);
        if (st)
            break;
        svam__component_label(comps, i, what, sizeof what);
        if (svam_mesh_report_is_solid(&r)) {
            int changed = 0;
            if (o->repair & SVAM_REPAIR_DEGENERATE)
                st = flatten_solid(ctx, comps[i].mesh, &out->meshes[i], &changed, line,
                                   sizeof line);
            if (st) {
                st = svam__prefix(ctx, st, "%s", what);
                break;
            }
            if (changed) {
                out->inputs[i].mesh = &out->meshes[i];
                svam__report_warn(rep, "%s repaired: %s", what, line);
                repaired++;
            }
            continue;
        }
        st = repair_one(ctx, comps[i].mesh, o, &out->meshes[i], line, sizeof line, uline,
                        sizeof uline);
        if (st) {
            st = svam__prefix(ctx, st, "%s", what);
            break;
        }
        out->inputs[i].mesh = &out->meshes[i];
        if (strcmp(line, "nothing to repair") || !uline[0])
            svam__report_warn(rep, "%s repaired: %s", what, line);
        if (uline[0])
            svam__report_warn(rep, "%s repaired: %s", what, uline);
        repaired++;
    }
    if (st) {
        svam__repaired_free(ctx, out);
        return st;
    }
    /* one line for the run: what was done to each component is in the report's warnings */
    if (repaired)
        svam__log(ctx, 0, "repair: %lu of %lu components repaired (see the warnings)",
                  (unsigned long)repaired, (unsigned long)n);
    else
        svam__log(ctx, 0, "repair: nothing to repair (every component is a valid solid)");
    return SVAM_OK;
}
