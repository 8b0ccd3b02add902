/* csg/csg.c — exact Boolean of two closed triangle meshes: options, snapping to the
 * integer grid, integer support and edge planes; the driver. (Candidate pairs are in
 * candidates.c, per-triangle BSP splitting in bsp.c, classification by exact ray casting
 * in classify.c, the output and its rounding in output.c, the final check in check.c.)
 * Based on: plane-based geometry (Bernstein & Fussell 2009; Campen & Kobbelt 2010,
 * "Exact and robust (self-)intersections for polygonal meshes"), per-face BSPs as in
 * Nehring-Wirxel, Trettner & Kobbelt 2021 (localised here by the triangle itself and
 * random insertion order, Paterson & Yao 1990), winding numbers by ray casting with
 * Simulation of Simplicity (Edelsbrunner & Mücke 1990). */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdlib.h>

void svam_csg_options_init(svam_csg_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
    opt->check_inputs = 1;
}

void svam_csg_result_free(svam_ctx *ctx, svam_csg_result *out)
{
    if (!out)
        return;
    svam_mesh_free(ctx, &out->mesh);
    svam__free(ctx, out->tri_source);
    svam__free(ctx, out->tri_face);
    memset(out, 0, sizeof *out);
}

/* ---- snapping and planes ------------------------------------------------------------ */

static int32_t add_plane(csg_state *S, int64_t a, int64_t b, int64_t c, int64_t d)
{
    svam__plane p;
    p.a = (double)a;
    p.b = (double)b;
    p.c = (double)c;
    p.d = (double)d;
    if (S->planes.len < S->planes.cap) /* reserved up front: the common case */
        SVAM__VEC_AT(&S->planes, svam__plane, S->planes.len++) = p;
    else if (svam__vec_push(S->ctx, &S->planes, &p, 1) != SVAM_OK)
        return -1;
    return (int32_t)(S->planes.len - 1);
}

double svam_csg_grid_step(double extent)
{
    double step;
    int e;
    if (!(extent > 0 && extent < HUGE_VAL))
        return 0.0;
    frexp(extent / CSG_GRID_SPAN, &e);
    step = ldexp(1.0, e);
    while (extent / (step * 0.5) <= CSG_GRID_SPAN)
        step *= 0.5;
    while (extent / step > CSG_GRID_SPAN)
        step *= 2.0;
    return step;
}

static double snap_coordinate(double x, double step)
{
    return step > 0 ? floor(x / step + 0.5) * step : x;
}

svam_status svam_csg_snapped_volume(svam_ctx *ctx, const svam_mesh *m, double step,
                                    double *volume)
{
    svam_mesh snapped = *m;
    double *V = (double *)svam__malloc_array(ctx, 3 * m->nv + 1, sizeof(double));
    size_t i;
    *volume = 0.0;
    if (!V)
        return svam__nomem(ctx, "csg snapped volume");
    for (i = 0; i < 3 * m->nv; i++)
        V[i] = snap_coordinate(m->V[i], step);
    snapped.V = V;
    *volume = svam_mesh_volume(&snapped); /* its exact summation, on the moved vertices */
    svam__free(ctx, V);
    return SVAM_OK;
}

static svam_status choose_step(csg_state *S, const svam_mesh *a, const svam_mesh *b,
                               const svam_csg_options *opt)
{
    double lo[3], hi[3], ext = 0.0, step;
    size_t i;
    int k, e;
    for (k = 0; k < 3; k++) {
        lo[k] = HUGE_VAL;
        hi[k] = -HUGE_VAL;
    }
    for (i = 0; i < a->nv + b->nv; i++) {
        const double *p = i < a->nv ? a->V + 3 * i : b->V + 3 * (i - a->nv);
        for (k = 0; k < 3; k++) {
            if (p[k] < lo[k])
                lo[k] = p[k];
            if (p[k] > hi[k])
                hi[k] = p[k];
        }
    }
    if (a->nv + b->nv == 0)
        for (k = 0; k < 3; k++)
            lo[k] = hi[k] = 0.0;
    for (k = 0; k < 3; k++)
        if (hi[k] - lo[k] > ext)
            ext = hi[k] - lo[k];
    if (!(ext < HUGE_VAL))
        return svam__fail(S->ctx, SVAM_E_INVALID_ARG, "csg: coordinates out of range");
    if (opt && opt->grid_step > 0.0) {
        frexp(opt->grid_step, &e);
        step = ldexp(1.0, e - 1);
        if (ext / step > CSG_GRID_SPAN)
            return svam__fail(S->ctx, SVAM_E_LIMIT,
                              "csg: grid_step %g gives %.0f steps across the inputs (at most %d)",
                              opt->grid_step, ext / step, CSG_GRID_SPAN);
    } else {
        step = ext == 0.0 ? 1.0 : svam_csg_grid_step(ext);
    }
    S->step = step;
    for (k = 0; k < 3; k++)
        S->origin[k] = floor(0.5 * (lo[k] + hi[k]) / step + 0.5) * step;
    return SVAM_OK;
}

/* The axis of the largest component of a support plane's normal. */
static int sup_axis(const svam__plane *n)
{
    int ax = fabs(n->b) > fabs(n->a) ? 1 : 0;
    return fabs(n->c) > fabs(ax ? n->b : n->a) ? 2 : ax;
}

/* Coefficients of the plane through edge (corner (j+2)%3 -> corner j) of triangle t that
 * contains the direction of axis ax (n = e × axis), and the sign of the triangle's third
 * corner on it. */
static int edge_coeffs(const csg_mesh *M, uint32_t t, int j, int ax, int64_t mm[4])
{
    const int64_t *p0 = M->P + 3 * M->T[3 * t + (j + 2) % 3], *p1 = M->P + 3 * M->T[3 * t + j];
    const int64_t *p2 = M->P + 3 * M->T[3 * t + (j + 1) % 3];
    int64_t e[3], val;
    int k;
    for (k = 0; k < 3; k++)
        e[k] = p1[k] - p0[k];
    if (ax == 0) {
        mm[0] = 0; mm[1] = e[2]; mm[2] = -e[1];
    } else if (ax == 1) {
        mm[0] = -e[2]; mm[1] = 0; mm[2] = e[0];
    } else {
        mm[0] = e[1]; mm[1] = -e[0]; mm[2] = 0;
    }
    mm[3] = -(mm[0] * p0[0] + mm[1] * p0[1] + mm[2] * p0[2]);
    val = mm[0] * p2[0] + mm[1] * p2[1] + mm[2] * p2[2] + mm[3];
    return (val > 0) - (val < 0);
}

/* Reference (2·plane + flip) to a new edge plane of triangle t, oriented so that the
 * triangle is on its <= 0 side; -1 when out of memory. */
static int32_t new_edge_ref(csg_state *S, const csg_mesh *M, uint32_t t, int j)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    int64_t mm[4];
    int side = edge_coeffs(M, t, j, sup_axis(&pl[M->sup[t]]), mm);
    int32_t id = add_plane(S, mm[0], mm[1], mm[2], mm[3]);
    return id < 0 ? -1 : 2 * id + (side > 0 ? 1 : 0);
}

void svam__csg_edge_plane(const csg_state *S, int mi, uint32_t t, int j, svam__plane *out)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    int64_t mm[4];
    int side;
    if (M->bnd[3 * t + j] >= 0) {
        svam__csg_oriented(out, pl, M->bnd[3 * t + j]);
        return;
    }
    side = edge_coeffs(M, t, j, sup_axis(&pl[M->sup[t]]), mm);
    out->a = (double)(side > 0 ? -mm[0] : mm[0]);
    out->b = (double)(side > 0 ? -mm[1] : mm[1]);
    out->c = (double)(side > 0 ? -mm[2] : mm[2]);
    out->d = (double)(side > 0 ? -mm[3] : mm[3]);
}

csg_fe svam__csg_fe(const csg_state *S, const csg_frag *f, uint32_t i)
{
    const csg_mesh *M = &S->m[f->mesh];
    csg_fe e;
    if (f->off != CSG_WHOLE)
        return SVAM__VEC_AT(&S->fes, csg_fe, f->off + i);
    e.ref = M->bnd[3 * f->tri + i] >= 0 ? M->bnd[3 * f->tri + i] : -1 - (int32_t)i;
    e.vid = (int32_t)S->vmap[S->vbase[f->mesh] + M->T[3 * f->tri + i]];
    return e;
}

void svam__csg_fe_plane(const csg_state *S, const csg_frag *f, uint32_t i, svam__plane *out)
{
    int32_t ref = svam__csg_fe(S, f, i).ref;
    if (ref >= 0)
        svam__csg_oriented(out, (const svam__plane *)S->planes.data, ref);
    else
        svam__csg_edge_plane(S, f->mesh, f->tri, -1 - ref, out);
}

/* Edge planes of the triangles that have candidates (the BSPs, and the triangles that
 * cut them, need them as planes); the others' are made where they are used
 * (svam__csg_edge_plane). The two triangles on an edge of the input (exactly welded:
 * same snapped endpoints) share its plane when their normals have the same dominant
 * axis: a point built on that edge from both sides then has two planes in common. */
static svam_status edge_planes(csg_state *S, int mi)
{
    csg_mesh *M = &S->m[mi];
    const svam__topo *tp = &S->topo[mi];
    const svam__plane *pl;
    size_t t, e;
#define CSG_NEEDS_PLANES(t) (S->coff[mi][(t) + 1] > S->coff[mi][t] || S->soff[mi][(t) + 1] > S->soff[mi][t])
    /* half-edge 3t+k runs from corner k to k+1: bnd slot (k+1)%3 (bnd order E20, E01, E12,
       so that vertex i of the root polygon is corner i) */
    for (e = 0; e < tp->ne; e++) {
        uint32_t h0, h1, t0, t1;
        int j0, j1;
        int32_t ref;
        if (tp->edge[e + 1] - tp->edge[e] != 2)
            continue;
        h0 = tp->he[tp->edge[e]];
        h1 = tp->he[tp->edge[e] + 1];
        t0 = h0 / 3;
        t1 = h1 / 3;
        if (t0 == t1 || M->sup[t0] < 0 || M->sup[t1] < 0 || !(CSG_NEEDS_PLANES(t0) || CSG_NEEDS_PLANES(t1)))
            continue;
        pl = (const svam__plane *)S->planes.data;
        if (sup_axis(&pl[M->sup[t0]]) != sup_axis(&pl[M->sup[t1]]))
            continue;
        j0 = (int)(h0 % 3 + 1) % 3;
        j1 = (int)(h1 % 3 + 1) % 3;
        ref = new_edge_ref(S, M, t0, j0);
        if (ref < 0)
            return svam__nomem(S->ctx, "csg planes");
        M->bnd[3 * t0 + j0] = ref;
        pl = (const svam__plane *)S->planes.data;
        M->bnd[3 * t1 + j1] =
            (ref & ~1) + (svam__csg_plane_at(&pl[ref >> 1], M->P + 3 * M->T[3 * t1 + (j1 + 1) % 3]) > 0 ? 1 : 0);
    }
    for (t = 0; t < M->nt; t++) {
        int j;
        if (M->sup[t] < 0 || !CSG_NEEDS_PLANES(t))
            continue;
        for (j = 0; j < 3; j++)
            if (M->bnd[3 * t + j] < 0) {
                M->bnd[3 * t + j] = new_edge_ref(S, M, (uint32_t)t, j);
                if (M->bnd[3 * t + j] < 0)
                    return svam__nomem(S->ctx, "csg planes");
            }
    }
#undef CSG_NEEDS_PLANES
    return SVAM_OK;
}

/* Grid coordinates, boxes and support planes (outward normals) of mesh mi; the edge
 * planes come later (edge_planes), for the triangles that need them. */
static svam_status snap_mesh(csg_state *S, const svam_mesh *m, int mi)
{
    csg_mesh *M = &S->m[mi];
    size_t i, t;
    int k;
    M->nv = m->nv;
    M->nt = m->nt;
    M->T = m->T;
    M->P = (int64_t *)svam__malloc_array(S->ctx, 3 * (m->nv ? m->nv : 1), sizeof(int64_t));
    M->sup = (int32_t *)svam__malloc_array(S->ctx, m->nt ? m->nt : 1, sizeof(int32_t));
    M->bnd = (int32_t *)svam__malloc_array(S->ctx, 3 * (m->nt ? m->nt : 1), sizeof(int32_t));
    M->cop = (uint8_t *)svam__calloc(S->ctx, m->nt ? m->nt : 1, 1);
    M->box = (int32_t *)svam__malloc_array(S->ctx, 6 * (m->nt ? m->nt : 1), sizeof(int32_t));
    if (!M->P || !M->sup || !M->bnd || !M->cop || !M->box)
        return svam__nomem(S->ctx, "csg snapped mesh");
    for (i = 0; i < m->nv; i++)
        for (k = 0; k < 3; k++)
            M->P[3 * i + k] = (int64_t)floor((m->V[3 * i + k] - S->origin[k]) / S->step + 0.5);
    for (t = 0; t < m->nt; t++) {
        const int64_t *p[3];
        int64_t u[3], v[3], n[3];
        int j;
        for (j = 0; j < 3; j++)
            p[j] = M->P + 3 * m->T[3 * t + j];
        for (k = 0; k < 3; k++) {
            int64_t l = p[0][k], h = p[0][k];
            for (j = 1; j < 3; j++) {
                if (p[j][k] < l)
                    l = p[j][k];
                if (p[j][k] > h)
                    h = p[j][k];
            }
            M->box[6 * t + k] = (int32_t)l;
            M->box[6 * t + 3 + k] = (int32_t)h;
            u[k] = p[1][k] - p[0][k];
            v[k] = p[2][k] - p[0][k];
        }
        n[0] = u[1] * v[2] - u[2] * v[1];
        n[1] = u[2] * v[0] - u[0] * v[2];
        n[2] = u[0] * v[1] - u[1] * v[0];
        M->sup[t] = -1;
        M->bnd[3 * t] = M->bnd[3 * t + 1] = M->bnd[3 * t + 2] = -1;
        if (!n[0] && !n[1] && !n[2])
            continue; /* collapsed by snapping or degenerate: no area, no part in the result */
        M->sup[t] = add_plane(S, n[0], n[1], n[2], -(n[0] * p[0][0] + n[1] * p[0][1] + n[2] * p[0][2]));
        if (M->sup[t] < 0)
            return svam__nomem(S->ctx, "csg planes");
    }
    return SVAM_OK;
}

svam_status svam__csg_bvh_query(svam_ctx *ctx, const svam__bvh *b, const double q[6],
                                svam__bvh_hit_fn fn, void *user)
{
    uint32_t stack[256];
    size_t top = 0;
    svam_status st = SVAM_OK;
    if (b->nnodes == 0)
        return SVAM_OK;
    stack[top++] = 0;
    while (top > 0 && st == SVAM_OK) {
        uint32_t nd = stack[--top];
        if (!svam__csg_box_overlap(b->nbox + 6 * (size_t)nd, q))
            continue;
        if (b->left[nd] == SVAM_NONE) {
            uint32_t i;
            for (i = b->first[nd]; i < b->first[nd] + b->count[nd] && st == SVAM_OK; i++)
                if (svam__csg_box_overlap(b->box + 6 * (size_t)i, q))
                    st = fn(user, b->perm[i]);
        } else if (top + 2 > sizeof stack / sizeof stack[0]) {
            return svam__bvh_query(ctx, b, q, fn, user); /* never for median-split trees */
        } else {
            stack[top++] = b->left[nd] + 1;
            stack[top++] = b->left[nd];
        }
    }
    return st;
}

/* ---- driver ------------------------------------------------------------------------- */

/* 6 × signed volume, relative to the first vertex (a sign test: plain summation). */
static double signed_volume6(const svam_mesh *m)
{
    const double *o = m->V;
    double v = 0.0;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                     *c = m->V + 3 * m->T[3 * t + 2];
        double ax = a[0] - o[0], ay = a[1] - o[1], az = a[2] - o[2];
        double bx = b[0] - o[0], by = b[1] - o[1], bz = b[2] - o[2];
        double cx = c[0] - o[0], cy = c[1] - o[1], cz = c[2] - o[2];
        v += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
    }
    return v;
}

/* Closed, oriented, edge-manifold (vertices welded by exact position): every edge used by
 * exactly two triangles in opposite directions; and outward overall (positive volume). */
static svam_status check_input(svam_ctx *ctx, const svam_mesh *m, const svam__topo *tp,
                               const char *what)
{
    size_t e;
    for (e = 0; e < tp->ne; e++) {
        uint32_t n = tp->edge[e + 1] - tp->edge[e];
        uint32_t h0 = tp->he[tp->edge[e]];
        uint32_t u = SVAM__HE_FROM(tp, h0), v = SVAM__HE_TO(tp, h0);
        if (n == 1)
            return svam__fail(ctx, SVAM_E_BAD_MESH,
                              "csg input %s is open: the edge of vertices %u-%u (triangle %u) "
                              "has one triangle", what, (unsigned)tp->rep[u], (unsigned)tp->rep[v],
                              (unsigned)(h0 / 3));
        {
            /* shells touching along an edge use it 4, 6, ... times: fine when balanced */
            uint32_t k, fwd = 0;
            for (k = tp->edge[e]; k < tp->edge[e + 1]; k++)
                fwd += SVAM__HE_FROM(tp, tp->he[k]) == u;
            if (2 * fwd != n)
                return svam__fail(ctx, SVAM_E_BAD_MESH,
                                  "csg input %s is %s at the edge of vertices %u-%u (%u triangles, "
                                  "%u one way)", what,
                                  n == 2 ? "not consistently oriented" : "not closed and manifold",
                                  (unsigned)tp->rep[u], (unsigned)tp->rep[v], (unsigned)n,
                                  (unsigned)fwd);
        }
    }
    if (m->nt && !(signed_volume6(m) > 0))
        return svam__fail(ctx, SVAM_E_BAD_MESH,
                          "csg input %s is inside out (its volume is not positive)", what);
    return SVAM_OK;
}

/* Free the block of pointer lvalue p and clear p (so that state_free can run after). */
#define FREE_CLEAR(ctx, p) \
    do {                   \
        svam__free(ctx, p); \
        (p) = NULL;        \
    } while (0)

/* What only the classification still needed: the output's arrays then reuse it. */
static void release_classification(csg_state *S)
{
    int i;
    for (i = 0; i < 2; i++) {
        FREE_CLEAR(S->ctx, S->m[i].cop);
        FREE_CLEAR(S->ctx, S->m[i].box);
        FREE_CLEAR(S->ctx, S->coff[i]);
        FREE_CLEAR(S->ctx, S->cand[i]);
        FREE_CLEAR(S->ctx, S->soff[i]);
        FREE_CLEAR(S->ctx, S->scand[i]);
        FREE_CLEAR(S->ctx, S->grid[i].off);
        FREE_CLEAR(S->ctx, S->grid[i].item);
        svam__topo_free(S->ctx, &S->topo[i]);
    }
}

void svam__csg_release_scratch(csg_state *S)
{
    int i;
    release_classification(S);
    for (i = 0; i < 2; i++)
        FREE_CLEAR(S->ctx, S->m[i].bnd);
    svam__vec_free(S->ctx, &S->hslot);
    svam__vec_free(S->ctx, &S->hcache);
    svam__vec_free(S->ctx, &S->verts);
    svam__vec_free(S->ctx, &S->frags);
    svam__vec_free(S->ctx, &S->fes);
}

static void state_free(csg_state *S)
{
    int i;
    svam__csg_release_scratch(S);
    for (i = 0; i < 2; i++) {
        svam__free(S->ctx, S->m[i].P);
        svam__free(S->ctx, S->m[i].sup);
    }
    svam__free(S->ctx, S->vmap);
    svam__vec_free(S->ctx, &S->planes);
}

/* The input vertices become exact vertex records; copies of one snapped position (an STL
 * triangle soup, or A and B sharing vertices) are merged into the first: vmap (#nvA+nvB)
 * maps an input vertex to its record. */
static svam_status original_vertices(csg_state *S)
{
    size_t n = S->m[0].nv + S->m[1].nv, i;
    uint64_t *key = (uint64_t *)svam__malloc_array(S->ctx, n ? n : 1, sizeof(uint64_t));
    uint32_t *val = (uint32_t *)svam__malloc_array(S->ctx, n ? n : 1, sizeof(uint32_t));
    svam_status st = SVAM_OK;
    S->vbase[0] = 0;
    S->vbase[1] = (uint32_t)S->m[0].nv;
    S->vmap = (uint32_t *)svam__malloc_array(S->ctx, n ? n : 1, sizeof(uint32_t));
    if (!key || !val || !S->vmap) {
        st = svam__nomem(S->ctx, "csg vertices");
        goto done;
    }
    for (i = 0; i < n; i++) {
        const int64_t *p = i < S->m[0].nv ? S->m[0].P + 3 * i : S->m[1].P + 3 * (i - S->m[0].nv);
        key[i] = ((uint64_t)(p[0] + 65536) << 34) | ((uint64_t)(p[1] + 65536) << 17) |
                 (uint64_t)(p[2] + 65536);
        val[i] = (uint32_t)i;
    }
    st = svam__radix_sort_u64(S->ctx, key, val, n);
    if (!st && svam__vec_reserve(S->ctx, &S->verts, n + n / 4 + 64))
        st = svam__nomem(S->ctx, "csg vertices"); /* + room for the first new vertices */
    for (i = 0; i < n && !st; i++) {
        uint32_t src = val[i];
        if (i > 0 && key[i] == key[i - 1]) {
            S->vmap[src] = S->vmap[val[i - 1]];
        } else {
            const int64_t *p = src < S->m[0].nv ? S->m[0].P + 3 * (size_t)src
                                                : S->m[1].P + 3 * ((size_t)src - S->m[0].nv);
            svam__vtx v;
            int k;
            v.p[0] = v.p[1] = v.p[2] = -1;
            for (k = 0; k < 3; k++) {
                v.h[k] = (double)p[k];
                v.e[k] = 0.0;
            }
            v.h[3] = 1.0;
            v.e[3] = 0.0;
            if (svam__vec_push(S->ctx, &S->verts, &v, 1))
                st = svam__nomem(S->ctx, "csg vertices");
            S->vmap[src] = (uint32_t)(S->verts.len - 1);
        }
    }
    S->norig = (uint32_t)S->verts.len;
done:
    svam__free(S->ctx, key);
    svam__free(S->ctx, val);
    return st;
}

static svam_status run_once(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b,
                            svam_csg_op op, const svam_csg_options *opt, svam_csg_result *out,
                            int thorough)
{
    csg_state S;
    svam_status st;
    int check = opt ? opt->check_inputs : 1;
    memset(&S, 0, sizeof S);
    S.ctx = ctx;
    S.op = op;
    S.thorough = thorough;
    S.inputs_checked = check;
    S.float_output = opt ? opt->float_output : 0;
    svam__vec_init(&S.planes, sizeof(svam__plane));
    svam__vec_init(&S.verts, sizeof(svam__vtx));
    svam__vec_init(&S.frags, sizeof(csg_frag));
    svam__vec_init(&S.fes, sizeof(csg_fe));
    svam__vec_init(&S.hslot, sizeof(int32_t));
    svam__vec_init(&S.hcache, sizeof(svam__hom));
    st = svam__topo_build(ctx, a, &S.topo[0]);
    if (!st)
        st = svam__topo_build(ctx, b, &S.topo[1]);
    if (!st && check)
        st = check_input(ctx, a, &S.topo[0], "A");
    if (!st && check)
        st = check_input(ctx, b, &S.topo[1], "B");
    if (!st)
        st = svam__progress(ctx, "csg", 0.05);
    if (!st)
        st = choose_step(&S, a, b, opt);
    if (!st && svam__vec_reserve(ctx, &S.planes, 2 * (a->nt + b->nt)))
        st = svam__nomem(ctx, "csg planes"); /* a support plane per triangle, room for edges */
    if (!st)
        st = snap_mesh(&S, a, 0);
    if (!st)
        st = snap_mesh(&S, b, 1);
    if (!st)
        st = original_vertices(&S);
    if (!st)
        st = svam__progress(ctx, "csg", 0.06);
    if (!st)
        st = svam__csg_find_candidates(&S);
    if (!st)
        st = edge_planes(&S, 0);
    if (!st)
        st = edge_planes(&S, 1);
    if (!st)
        st = svam__progress(ctx, "csg", 0.1);
    if (!st)
        st = svam__csg_split_all(&S);
    if (!st)
        st = svam__progress(ctx, "csg", 0.5);
    if (!st)
        st = svam__csg_build_ray_grid(&S, 0);
    if (!st)
        st = svam__csg_build_ray_grid(&S, 1);
    if (!st)
        st = svam__csg_classify_all(&S);
    if (!st)
        st = svam__progress(ctx, "csg", 0.7);
    if (!st)
        release_classification(&S);
    if (!st)
        st = svam__csg_output(&S, out);
    if (!st)
        out->grid_step_used = S.step;
    state_free(&S);
    if (st)
        svam_csg_result_free(ctx, out);
    return st;
}

svam_status svam_csg_boolean(svam_ctx *ctx, const svam_mesh *a, const svam_mesh *b,
                             svam_csg_op op, const svam_csg_options *opt,
                             svam_csg_result *out)
{
    svam_status st;
    if (out)
        memset(out, 0, sizeof *out);
    if (!ctx || !a || !b || !out)
        return ctx ? svam__fail(ctx, SVAM_E_INVALID_ARG, "csg: NULL argument") : SVAM_E_INVALID_ARG;
    if (op != SVAM_CSG_UNION && op != SVAM_CSG_INTERSECTION && op != SVAM_CSG_DIFFERENCE)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "csg: unknown operation %d", (int)op);
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_csg_options"))
        return SVAM_E_INVALID_ARG;
    if ((a->nv + b->nv) >= (size_t)INT32_MAX / 2 || a->nt >= (size_t)INT32_MAX / 8 ||
        b->nt >= (size_t)INT32_MAX / 8)
        return svam__fail(ctx, SVAM_E_LIMIT, "csg: meshes too large");
    st = svam__mesh_validate(ctx, a);
    if (st)
        return svam__prefix(ctx, st, "csg input A");
    st = svam__mesh_validate(ctx, b);
    if (st)
        return svam__prefix(ctx, st, "csg input B");
    st = run_once(ctx, a, b, op, opt, out, 0);
    if (st == SVAM_E_INTERNAL) {
        /* the fast search for self-intersections that snapping creates missed one (the
           result failed its check): redo with every pair of nearby triangles */
        svam__log(ctx, 0, "%s; retrying with the thorough self-intersection search",
                  ctx->message); /* the message starts with "csg: " */
        st = run_once(ctx, a, b, op, opt, out, 1);
    }
    return st;
}
