/* csg/csg.c — exact Boolean of two closed triangle meshes: snapping, integer planes,
 * per-triangle BSP splitting by the other mesh's planes; the driver. (Classification by
 * exact ray casting is in classify.c.)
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
    } else if (ext == 0.0) {
        step = 1.0;
    } else {
        frexp(ext / CSG_GRID_SPAN, &e);
        step = ldexp(1.0, e);
        while (ext / (step * 0.5) <= CSG_GRID_SPAN)
            step *= 0.5;
        while (ext / step > CSG_GRID_SPAN)
            step *= 2.0;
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

static int box_overlap6(const double *a, const double *q)
{
    return a[0] <= q[3] && q[0] <= a[3] && a[1] <= q[4] && q[1] <= a[4] && a[2] <= q[5] &&
           q[2] <= a[5];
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
        if (!box_overlap6(b->nbox + 6 * (size_t)nd, q))
            continue;
        if (b->left[nd] == SVAM_NONE) {
            uint32_t i;
            for (i = b->first[nd]; i < b->first[nd] + b->count[nd] && st == SVAM_OK; i++)
                if (box_overlap6(b->box + 6 * (size_t)i, q))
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

/* ---- candidate pairs ---------------------------------------------------------------- */

typedef struct pair_acc {
    csg_state *S;
    svam__vec pairs; /* uint32 pairs (a, b) */
} pair_acc;

static svam_status on_pair(void *user, uint32_t i, uint32_t j)
{
    pair_acc *pa = (pair_acc *)user;
    uint32_t p[2];
    p[0] = i;
    p[1] = j;
    return svam__vec_push(pa->S->ctx, &pa->pairs, p, 2);
}

static svam_status build_boxes(csg_state *S, int mi, double **out)
{
    csg_mesh *M = &S->m[mi];
    double *bx = (double *)svam__malloc_array(S->ctx, 6 * (M->nt ? M->nt : 1), sizeof(double));
    size_t t;
    int k;
    if (!bx)
        return svam__nomem(S->ctx, "csg boxes");
    for (t = 0; t < M->nt; t++)
        for (k = 0; k < 6; k++)
            bx[6 * t + k] = (double)M->box[6 * t + k];
    *out = bx;
    return SVAM_OK;
}

static svam_status csr_from_pairs(csg_state *S, const uint32_t *pr, size_t np, int side)
{
    int other = 1 - side;
    size_t nt = S->m[side].nt, i;
    uint32_t *off = (uint32_t *)svam__calloc(S->ctx, nt + 1, sizeof(uint32_t));
    uint32_t *lst = (uint32_t *)svam__malloc_array(S->ctx, np ? np : 1, sizeof(uint32_t));
    if (!off || !lst) {
        svam__free(S->ctx, off);
        svam__free(S->ctx, lst);
        return svam__nomem(S->ctx, "csg candidates");
    }
    for (i = 0; i < np; i++)
        off[pr[2 * i + side] + 1]++;
    for (i = 0; i < nt; i++)
        off[i + 1] += off[i];
    for (i = 0; i < np; i++)
        lst[off[pr[2 * i + side]]++] = pr[2 * i + other];
    for (i = nt; i > 0; i--)
        off[i] = off[i - 1];
    off[0] = 0;
    S->coff[side] = off;
    S->cand[side] = lst;
    return SVAM_OK;
}

/* Does triangle s (mesh ms) reach into the interior of triangle t (mesh mt)? 0 when
 * exactly not: s's vertices not shared with t lie strictly on one side of t's plane, or
 * t's unshared vertices strictly on one side of s's plane (shared = same snapped point). */
static int reaches(const csg_state *S, int mt, uint32_t t, int ms, uint32_t s)
{
    const csg_mesh *M = &S->m[mt], *O = &S->m[ms];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    uint32_t it[3], is[3];
    int j, k, pass;
    if (M->sup[t] < 0 || O->sup[s] < 0)
        return 0;
    for (j = 0; j < 3; j++) {
        it[j] = S->vmap[S->vbase[mt] + M->T[3 * t + j]];
        is[j] = S->vmap[S->vbase[ms] + O->T[3 * s + j]];
    }
    for (pass = 0; pass < 2; pass++) {
        const csg_mesh *X = pass ? O : M, *Y = pass ? M : O;
        uint32_t x = pass ? s : t, y = pass ? t : s;
        const uint32_t *ix = pass ? is : it, *iy = pass ? it : is;
        int lt = 0, gt = 0, zns = 0, nns = 0;
        for (j = 0; j < 3; j++) {
            int shared = 0;
            int64_t v;
            for (k = 0; k < 3; k++)
                shared |= iy[j] == ix[k];
            if (shared)
                continue;
            nns++;
            v = svam__csg_plane_at(&pl[X->sup[x]], Y->P + 3 * Y->T[3 * y + j]);
            lt |= v < 0;
            gt |= v > 0;
            zns += v == 0;
        }
        if (nns > 0 && zns == 0 && (!lt || !gt))
            return 0;
        if (nns == 1 && zns == 1) {
            /* coplanar neighbours across a shared edge: apart when y's third vertex is
               outside x across that edge */
            int e;
            for (e = 0; e < 3; e++) {
                /* bnd[e] of x is the edge (corner (e+2)%3 -> corner e) */
                uint32_t a0 = ix[(e + 2) % 3], a1 = ix[e];
                int sa = 0, sb = 0;
                for (k = 0; k < 3; k++) {
                    sa |= iy[k] == a0;
                    sb |= iy[k] == a1;
                }
                if (sa && sb) {
                    svam__plane E;
                    svam__csg_edge_plane(S, pass ? ms : mt, x, e, &E);
                    for (k = 0; k < 3; k++)
                        if (iy[k] != a0 && iy[k] != a1 &&
                            svam__csg_plane_at(&E, Y->P + 3 * Y->T[3 * y + k]) > 0)
                            return 0;
                }
            }
        }
    }
    return 1;
}

typedef struct self_acc {
    csg_state *S;
    int mi;
    uint32_t t;
    svam__vec pairs;
} self_acc;

static svam_status on_self_pair(void *user, uint32_t i, uint32_t j)
{
    self_acc *sa = (self_acc *)user;
    uint32_t p[4];
    if (!reaches(sa->S, sa->mi, i, sa->mi, j) && !reaches(sa->S, sa->mi, j, sa->mi, i))
        return SVAM_OK;
    p[0] = i;
    p[1] = j;
    p[2] = j;
    p[3] = i;
    return svam__vec_push(sa->S->ctx, &sa->pairs, p, 4);
}

static svam_status on_self_hit(void *user, uint32_t j)
{
    self_acc *sa = (self_acc *)user;
    uint32_t p[4];
    if (j == sa->t || (!reaches(sa->S, sa->mi, sa->t, sa->mi, j) &&
                       !reaches(sa->S, sa->mi, j, sa->mi, sa->t)))
        return SVAM_OK;
    p[0] = sa->t;
    p[1] = j;
    p[2] = j;
    p[3] = sa->t;
    return svam__vec_push(sa->S->ctx, &sa->pairs, p, 4);
}

/* Quantised key of a support plane up to orientation (unit normal to 2^-24, offset to
 * 1/256 step; the lowest bit: the normal was turned to make its largest component
 * positive). Equal planes get equal keys except at a quantum's edge (rare: the pair is
 * then left to the thorough rerun). */
static uint64_t plane_key(const svam__plane *p)
{
    double inv = 1.0 / sqrt(p->a * p->a + p->b * p->b + p->c * p->c), c[4];
    uint64_t h = 0;
    int k, big = 0, flip;
    c[0] = p->a;
    c[1] = p->b;
    c[2] = p->c;
    c[3] = p->d;
    for (k = 1; k < 3; k++)
        if (fabs(c[k]) > fabs(c[big]))
            big = k;
    flip = c[big] < 0;
    for (k = 0; k < 4; k++) {
        double q = (flip ? -c[k] : c[k]) * inv * (k < 3 ? 16777216.0 : 256.0);
        h = (h ^ (uint64_t)(int64_t)q) * 0x9e3779b97f4a7c15ULL;
        h ^= h >> 29;
    }
    return (h & ~(uint64_t)1) | (uint64_t)flip;
}

/* Faces of one input that snapping puts on one plane facing opposite ways (the bottoms of
 * a box, of a cavity in it and of an island in that, closer than a step): the sheets the
 * fast search would not pair (neither thin nor edge neighbours). One representative per
 * plane and orientation in a hash table; a triangle finding one of the other orientation
 * on its plane (exactly: its corners on that plane) is at risk, and so is that one. The
 * sheet's triangles seen before the other orientation appeared stay unmarked, but the
 * marked ones around them pair with them. */
static svam_status mark_coincident_sheets(csg_state *S, int mi, uint8_t *risky)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    size_t nt = M->nt, size = 16, t, h;
    uint64_t *key = (uint64_t *)svam__malloc_array(S->ctx, nt ? nt : 1, sizeof(uint64_t));
    uint32_t *slot;
    while (size < 2 * nt)
        size *= 2;
    slot = (uint32_t *)svam__malloc_array(S->ctx, size, sizeof(uint32_t));
    if (!key || !slot) {
        svam__free(S->ctx, key);
        svam__free(S->ctx, slot);
        return svam__nomem(S->ctx, "csg coincident sheets");
    }
    for (h = 0; h < size; h++)
        slot[h] = UINT32_MAX;
    for (t = 0; t < nt; t++) {
        size_t own = SIZE_MAX, other = SIZE_MAX;
        int j;
        if (M->sup[t] < 0)
            continue;
        key[t] = plane_key(&pl[M->sup[t]]);
        /* both orientations hash to the same run (the bit is not part of the index) */
        for (h = (size_t)(key[t] >> 1) & (size - 1); slot[h] != UINT32_MAX; h = (h + 1) & (size - 1)) {
            if (key[slot[h]] == key[t])
                own = h;
            else if (key[slot[h]] == (key[t] ^ 1))
                other = h;
        }
        if (own == SIZE_MAX)
            slot[h] = (uint32_t)t;
        if (other == SIZE_MAX)
            continue;
        for (j = 0; j < 3; j++)
            if (svam__csg_plane_at(&pl[M->sup[slot[other]]], M->P + 3 * M->T[3 * t + j]) != 0)
                break;
        if (j == 3)
            risky[t] = risky[slot[other]] = 1;
    }
    svam__free(S->ctx, key);
    svam__free(S->ctx, slot);
    return SVAM_OK;
}

/* Where the corners of t1 not shared with t0 (rec: snapped vertex records per corner) lie
 * on t0's plane, exactly: 0 strictly on one side (t1 meets the plane only in what they
 * share, so they are apart), 1 on both sides, 2 on one side or on it. */
static int plane_class(const csg_state *S, int mi, uint32_t t0, uint32_t t1, const uint32_t *rec)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    int lt = 0, gt = 0, zero = 0, q;
    for (q = 0; q < 3; q++) {
        uint32_t w = rec[3 * t1 + q];
        int64_t v;
        if (w == rec[3 * t0] || w == rec[3 * t0 + 1] || w == rec[3 * t0 + 2])
            continue;
        v = svam__csg_plane_at(&pl[M->sup[t0]], M->P + 3 * M->T[3 * t1 + q]);
        lt |= v < 0;
        gt |= v > 0;
        zero |= v == 0;
    }
    return lt && gt ? 1 : zero || !(lt || gt) ? 2 : 0;
}

/* t0 and t1 share exactly the vertex record of t0's corner c, and t1's other corners are
 * on t0's plane or on one side of it: t1 meets the plane in the hull of that vertex and
 * its corners Z on the plane. Apart when Z is beyond the line of an edge of t0 through
 * the vertex (its edge plane, positive) or on that line but on the far side of the
 * vertex from the edge. Exact. */
static int line_apart(const csg_state *S, int mi, uint32_t t0, int c, uint32_t t1,
                      const uint32_t *rec)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    const int64_t *v = M->P + 3 * M->T[3 * t0 + c], *z[2];
    int nz = 0, q, pass, i;
    for (q = 0; q < 3; q++) {
        const int64_t *w = M->P + 3 * M->T[3 * t1 + q];
        if (rec[3 * t1 + q] != rec[3 * t0 + c] && svam__csg_plane_at(&pl[M->sup[t0]], w) == 0)
            z[nz++] = w;
    }
    for (pass = 0; pass < 2; pass++) {
        /* bnd slot j is the edge from corner (j+2)%3 to corner j */
        int j = pass ? (c + 1) % 3 : c, far = pass ? (c + 1) % 3 : (c + 2) % 3;
        const int64_t *u = M->P + 3 * M->T[3 * t0 + far];
        svam__plane E;
        svam__csg_edge_plane(S, mi, t0, j, &E);
        for (i = 0; i < nz; i++) {
            int64_t e = svam__csg_plane_at(&E, z[i]), dot = 0;
            int k;
            if (e > 0)
                continue;
            for (k = 0; k < 3 && e == 0; k++)
                dot += (z[i][k] - v[k]) * (u[k] - v[k]);
            if (e < 0 || dot >= 0)
                break;
        }
        if (i == nz)
            return 1;
    }
    return 0;
}

/* Do t0 and t1, sharing one vertex record or more, meet beyond what they share? 0 when
 * exactly not (for an edge or more: reaches). */
static int fan_pair_meets(const csg_state *S, int mi, uint32_t t0, uint32_t t1, const uint32_t *rec)
{
    int c01 = plane_class(S, mi, t0, t1, rec), c10, c0 = -1, c1 = -1, j, k, n = 0;
    if (c01 == 0 || (c10 = plane_class(S, mi, t1, t0, rec)) == 0)
        return 0;
    for (j = 0; j < 3; j++)
        for (k = 0; k < 3; k++)
            if (rec[3 * t0 + j] == rec[3 * t1 + k]) {
                c0 = j;
                c1 = k;
                n++;
            }
    if (n == 1 && ((c01 == 2 && line_apart(S, mi, t0, c0, t1, rec)) ||
                   (c10 == 2 && line_apart(S, mi, t1, c1, t0, rec))))
        return 0;
    return reaches(S, mi, t0, mi, t1) || reaches(S, mi, t1, mi, t0);
}

/* Per vertex record, whether its fan is a proper star seen along a coordinate axis d:
 * every triangle around it has a normal component of one strict sign along d, and the
 * wedges around the vertex turn around it once (a ray from it, along the axis after d,
 * is in exactly one wedge, counted half-open). The projection is then one-to-one on each
 * triangle and the wedges' images meet only on common edges, so no two triangles of the
 * fan meet beyond what they share. The wedges close into cycles around every vertex of a
 * closed, balanced input (checked in check_input), and a vertex record where snapping
 * merged vertices holds several cycles, so turns twice or more. Accumulated triangle by
 * triangle: sg[r] has bit 2d for a positive component along d, bit 2d+1 for a negative
 * one, both for a zero one (the axis is then unusable), bit 6 for a degenerate triangle;
 * cr[3r+d] counts the wedges holding the ray (saturating at 2). Exact. */
static void star_accumulate(const csg_state *S, int mi, const uint32_t *rec, uint8_t *sg,
                            uint8_t *cr)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    size_t t;
    int c, d;
    for (t = 0; t < M->nt; t++) {
        const svam__plane *n;
        if (M->sup[t] < 0) {
            for (c = 0; c < 3; c++)
                sg[rec[3 * t + c]] |= 64;
            continue;
        }
        n = &pl[M->sup[t]];
        for (c = 0; c < 3; c++) {
            uint32_t r = rec[3 * t + c];
            const int64_t *v = M->P + 3 * M->T[3 * t + c], *pa = M->P + 3 * M->T[3 * t + (c + 1) % 3],
                          *pb = M->P + 3 * M->T[3 * t + (c + 2) % 3];
            for (d = 0; d < 3; d++) {
                double nd = (&n->a)[d];
                int w = (d + 2) % 3, in;
                int64_t aw = pa[w] - v[w], bw = pb[w] - v[w];
                if (!(nd > 0)) {
                    sg[r] |= (uint8_t)(nd < 0 ? 2 << (2 * d) : 3 << (2 * d));
                    /* turning clockwise in the projection: the wedge runs from b to a */
                    in = bw <= 0 && aw > 0;
                } else {
                    sg[r] |= (uint8_t)(1 << (2 * d));
                    in = aw <= 0 && bw > 0;
                }
                if (in && cr[3 * (size_t)r + d] < 2)
                    cr[3 * (size_t)r + d]++;
            }
        }
    }
}

/* Is record r's fan a proper star (star_accumulate)? */
static int star_ok(const uint8_t *sg, const uint8_t *cr, size_t r)
{
    int d;
    if (sg[r] & 64)
        return 0;
    for (d = 0; d < 3; d++) {
        int b = (sg[r] >> (2 * d)) & 3;
        if ((b == 1 || b == 2) && cr[3 * r + d] == 1)
            return 1;
    }
    return 0;
}

/* Snapping can make triangles that share a vertex or an edge (after snapping: the same
 * vertex record) cross each other: a fold, or a fan folded over itself at a vertex where
 * the surface is nearly flat. Fans that are proper stars (star_accumulate: nearly every
 * vertex) are apart as a whole; in the others every pair is tested exactly
 * (fan_pair_meets), once, from the fan of the lowest record it shares, and both of a
 * meeting pair are at risk. This covers every pair with a common snapped vertex, however
 * thin or fat. Without checked inputs the fans may not close, and every pair is tested. */
static svam_status mark_fan_pairs(csg_state *S, int mi, uint8_t *risky)
{
    const csg_mesh *M = &S->m[mi];
    size_t nt = M->nt, nr = S->norig, t, r;
    uint32_t *rec = (uint32_t *)svam__malloc_array(S->ctx, 3 * (nt ? nt : 1), sizeof(uint32_t));
    uint32_t *off = (uint32_t *)svam__calloc(S->ctx, nr + 2, sizeof(uint32_t));
    uint32_t *fan = NULL;
    uint8_t *sg = (uint8_t *)svam__calloc(S->ctx, nr ? nr : 1, 1);
    uint8_t *cr = (uint8_t *)svam__calloc(S->ctx, 3 * (nr ? nr : 1), 1);
    svam_status st = SVAM_OK;
    int j;
    if (!rec || !off || !sg || !cr) {
        st = svam__nomem(S->ctx, "csg fans");
        goto done;
    }
    for (t = 0; t < 3 * nt; t++)
        rec[t] = S->vmap[S->vbase[mi] + M->T[t]];
    star_accumulate(S, mi, rec, sg, cr);
    /* the fans of the other records, as lists: fan of r is fan[off[r] .. off[r+1]) */
    for (r = 0; r < nr; r++)
        sg[r] = (uint8_t)(S->inputs_checked && star_ok(sg, cr, r));
    for (t = 0; t < nt; t++)
        for (j = 0; j < 3 && M->sup[t] >= 0; j++)
            if (!sg[rec[3 * t + j]])
                off[rec[3 * t + j] + 2]++;
    for (r = 0; r < nr; r++)
        off[r + 2] += off[r + 1];
    fan = (uint32_t *)svam__malloc_array(S->ctx, off[nr + 1] ? off[nr + 1] : 1, sizeof(uint32_t));
    if (!fan) {
        st = svam__nomem(S->ctx, "csg fans");
        goto done;
    }
    for (t = 0; t < nt; t++)
        for (j = 0; j < 3 && M->sup[t] >= 0; j++)
            if (!sg[rec[3 * t + j]])
                fan[off[rec[3 * t + j] + 1]++] = (uint32_t)t;
    for (r = 0; r < nr; r++) {
        uint32_t a, b;
        for (a = off[r]; a < off[r + 1]; a++)
            for (b = a + 1; b < off[r + 1]; b++) {
                uint32_t t0 = fan[a], t1 = fan[b], low = (uint32_t)r;
                int k;
                if (t0 == t1 || (risky[t0] && risky[t1]))
                    continue;
                /* visit the pair from its lowest shared record only */
                for (j = 0; j < 3; j++)
                    for (k = 0; k < 3; k++)
                        if (rec[3 * t0 + j] == rec[3 * t1 + k] && rec[3 * t0 + j] < low)
                            low = rec[3 * t0 + j];
                if (low != r)
                    continue;
                if (!fan_pair_meets(S, mi, t0, t1, rec))
                    continue;
                /* a fold: whatever crosses one of them near it may cross its neighbours too */
                risky[t0] = risky[t1] = 1;
            }
    }
done:
    svam__free(S->ctx, rec);
    svam__free(S->ctx, off);
    svam__free(S->ctx, fan);
    svam__free(S->ctx, sg);
    svam__free(S->ctx, cr);
    return st;
}

/* Snapping moves vertices by up to about a step, so it can fold thin triangles and make
 * touching or very close parts of one input cross. Triangles at risk: thin ones (height
 * under 4 steps), those meeting a triangle they share a vertex or an edge with
 * (mark_fan_pairs: coincident faces of touching shells, folds) and coincident opposite
 * sheets (mark_coincident_sheets); each is paired with every triangle of its own mesh
 * near it that reaches into it, so the BSPs resolve the self-intersections and the winding numbers decide.
 * Result: CSR soff/scand. */
static svam_status find_self_candidates(csg_state *S, int mi)
{
    const csg_mesh *M = &S->m[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    svam__bvh tree;
    self_acc sa;
    svam_status st = SVAM_OK;
    size_t nt = M->nt, i, np, nrisky = 0;
    uint32_t *off = NULL, *lst = NULL;
    uint8_t *risky = NULL;
    double *bx = NULL;
    const uint32_t *pr;
    memset(&tree, 0, sizeof tree);
    sa.S = S;
    sa.mi = mi;
    svam__vec_init(&sa.pairs, sizeof(uint32_t));
    risky = (uint8_t *)svam__calloc(S->ctx, nt ? nt : 1, 1);
    if (!risky)
        st = svam__nomem(S->ctx, "csg self candidates");
    for (i = 0; i < nt && !st; i++) {
        const svam__plane *n;
        double l2 = 0.0, a2;
        int j, k;
        if (M->sup[i] < 0)
            continue;
        n = &pl[M->sup[i]];
        a2 = n->a * n->a + n->b * n->b + n->c * n->c; /* (2 area)^2 */
        for (j = 0; j < 3; j++) {
            const int64_t *p = M->P + 3 * M->T[3 * i + j], *q = M->P + 3 * M->T[3 * i + (j + 1) % 3];
            double d2 = 0.0;
            for (k = 0; k < 3; k++)
                d2 += (double)(q[k] - p[k]) * (double)(q[k] - p[k]);
            if (d2 > l2)
                l2 = d2;
        }
        if (a2 < 16.0 * l2) /* height = 2 area / longest edge < 4 steps */
            risky[i] = 1;
    }
    if (!st)
        st = mark_coincident_sheets(S, mi, risky);
    if (!st && !S->thorough)
        st = mark_fan_pairs(S, mi, risky);
    for (i = 0; i < nt; i++)
        nrisky += risky ? risky[i] : 0;
    if (!st && nt && (nrisky || S->thorough))
        st = build_boxes(S, mi, &bx);
    if (!st && bx)
        st = svam__bvh_build(S->ctx, bx, nt, &tree);
    if (!st && nt && S->thorough) {
        st = svam__bvh_self_pairs(S->ctx, &tree, on_self_pair, &sa);
        nrisky = 0;
    }
    for (i = 0; i < nt && !st && nrisky; i++) {
        double q[6];
        int k;
        if (!risky[i])
            continue;
        for (k = 0; k < 3; k++) {
            q[k] = bx[6 * i + k] - 2.0;
            q[3 + k] = bx[6 * i + 3 + k] + 2.0;
        }
        sa.t = (uint32_t)i;
        st = svam__csg_bvh_query(S->ctx, &tree, q, on_self_hit, &sa);
    }
    np = sa.pairs.len / 2;
    pr = (const uint32_t *)sa.pairs.data;
    if (!st) {
        off = (uint32_t *)svam__calloc(S->ctx, nt + 1, sizeof(uint32_t));
        lst = (uint32_t *)svam__malloc_array(S->ctx, np ? np : 1, sizeof(uint32_t));
        if (!off || !lst)
            st = svam__nomem(S->ctx, "csg self candidates");
    }
    if (!st) {
        for (i = 0; i < np; i++)
            off[pr[2 * i] + 1]++;
        for (i = 0; i < nt; i++)
            off[i + 1] += off[i];
        for (i = 0; i < np; i++)
            lst[off[pr[2 * i]]++] = pr[2 * i + 1];
        for (i = nt; i > 0; i--)
            off[i] = off[i - 1];
        off[0] = 0;
        S->soff[mi] = off;
        S->scand[mi] = lst;
        off = NULL;
        lst = NULL;
    }
    svam__free(S->ctx, off);
    svam__free(S->ctx, lst);
    svam__free(S->ctx, risky);
    svam__free(S->ctx, bx);
    svam__bvh_free(S->ctx, &tree);
    svam__vec_free(S->ctx, &sa.pairs);
    return st;
}

typedef struct query_acc {
    pair_acc *pa;
    uint32_t q;    /* querying triangle (of the larger mesh) */
    int qside;     /* which mesh it belongs to */
} query_acc;

static svam_status on_hit(void *user, uint32_t i)
{
    query_acc *qa = (query_acc *)user;
    return qa->qside == 0 ? on_pair(qa->pa, qa->q, i) : on_pair(qa->pa, i, qa->q);
}

/* Pairs of triangles (one of A, one of B) with overlapping closed integer boxes: a tree
 * over the smaller mesh, queried with each triangle of the larger one that overlaps the
 * smaller mesh's box (the larger mesh's boxes are converted one query at a time: most of
 * its triangles are usually far from the other mesh). */
static svam_status find_candidates(csg_state *S)
{
    double *bx = NULL, all[6];
    svam__bvh tree;
    pair_acc pa;
    svam_status st;
    int small = S->m[0].nt <= S->m[1].nt ? 0 : 1, big = 1 - small, k;
    size_t t;
    memset(&tree, 0, sizeof tree);
    pa.S = S;
    svam__vec_init(&pa.pairs, sizeof(uint32_t));
    st = build_boxes(S, small, &bx);
    if (!st && S->m[0].nt && S->m[1].nt) {
        st = svam__bvh_build(S->ctx, bx, S->m[small].nt, &tree);
        for (k = 0; k < 3; k++) {
            all[k] = HUGE_VAL;
            all[3 + k] = -HUGE_VAL;
        }
        for (t = 0; t < S->m[small].nt; t++)
            for (k = 0; k < 3; k++) {
                if (bx[6 * t + k] < all[k])
                    all[k] = bx[6 * t + k];
                if (bx[6 * t + 3 + k] > all[3 + k])
                    all[3 + k] = bx[6 * t + 3 + k];
            }
        for (t = 0; t < S->m[big].nt && !st; t++) {
            const int32_t *ib = S->m[big].box + 6 * t;
            double q[6];
            query_acc qa;
            if (ib[0] > all[3] || ib[3] < all[0] || ib[1] > all[4] || ib[4] < all[1] ||
                ib[2] > all[5] || ib[5] < all[2])
                continue;
            for (k = 0; k < 6; k++)
                q[k] = (double)ib[k];
            qa.pa = &pa;
            qa.q = (uint32_t)t;
            qa.qside = big;
            st = svam__csg_bvh_query(S->ctx, &tree, q, on_hit, &qa);
        }
    }
    svam__bvh_free(S->ctx, &tree);
    svam__free(S->ctx, bx);
    if (!st)
        st = csr_from_pairs(S, (const uint32_t *)pa.pairs.data, pa.pairs.len / 2, 0);
    if (!st)
        st = csr_from_pairs(S, (const uint32_t *)pa.pairs.data, pa.pairs.len / 2, 1);
    svam__vec_free(S->ctx, &pa.pairs);
    if (!st)
        st = svam__progress(S->ctx, "csg", 0.07);
    if (!st)
        st = find_self_candidates(S, 0);
    if (!st)
        st = find_self_candidates(S, 1);
    return st;
}

/* ---- per-triangle BSP --------------------------------------------------------------- */

int64_t svam__csg_plane_at(const svam__plane *p, const int64_t *x)
{
    return (int64_t)p->a * x[0] + (int64_t)p->b * x[1] + (int64_t)p->c * x[2] + (int64_t)p->d;
}

void svam__csg_oriented(svam__plane *out, const svam__plane *pl, int32_t ref)
{
    *out = pl[ref >> 1];
    if (ref & 1) {
        out->a = -out->a;
        out->b = -out->b;
        out->c = -out->c;
        out->d = -out->d;
    }
}

const svam__hom *svam__csg_hom(csg_state *S, uint32_t vid)
{
    int32_t *slot;
    if (S->hslot.len < S->verts.len) {
        size_t old = S->hslot.len, i;
        if (svam__vec_push(S->ctx, &S->hslot, NULL, S->verts.len - old)) {
            S->oom = 1;
            svam__nomem(S->ctx, "csg exact cache");
            return NULL;
        }
        for (i = old; i < S->hslot.len; i++)
            SVAM__VEC_AT(&S->hslot, int32_t, i) = -1;
    }
    slot = &SVAM__VEC_AT(&S->hslot, int32_t, vid);
    if (*slot < 0) {
        svam__hom h;
        svam__vtx_exact(&SVAM__VEC_AT(&S->verts, svam__vtx, vid), (const svam__plane *)S->planes.data, &h);
        if (svam__vec_push(S->ctx, &S->hcache, &h, 1)) {
            S->oom = 1;
            svam__nomem(S->ctx, "csg exact cache");
            return NULL;
        }
        *slot = (int32_t)(S->hcache.len - 1);
    }
    return &SVAM__VEC_AT(&S->hcache, svam__hom, *slot);
}

int svam__csg_side(csg_state *S, uint32_t vid, const svam__plane *q)
{
    const svam__vtx *v = &SVAM__VEC_AT(&S->verts, svam__vtx, vid);
    int s = svam__side_filter(v, q);
    const svam__hom *h;
    if (s)
        return s;
    if (v->p[0] < 0) {
        /* an input grid point: |a x + b y + c z| < 3·2^51 and |d| < 2^53 fit in int64 */
        int64_t val = (int64_t)q->a * (int64_t)v->h[0] + (int64_t)q->b * (int64_t)v->h[1] +
                      (int64_t)q->c * (int64_t)v->h[2] + (int64_t)q->d;
        return (val > 0) - (val < 0);
    }
    h = svam__csg_hom(S, vid);
    return h ? svam__side_hom(h, q) : -2;
}

static svam_status new_vertex(csg_state *S, int32_t p, int32_t q, int32_t r, int32_t *id)
{
    svam__vtx v;
    if (!svam__vtx_make(&v, (const svam__plane *)S->planes.data, p, q, r))
        return svam__fail(S->ctx, SVAM_E_INTERNAL, "csg: parallel planes at a split");
    if (svam__vec_push(S->ctx, &S->verts, &v, 1) != SVAM_OK)
        return svam__nomem(S->ctx, "csg vertices");
    *id = (int32_t)(S->verts.len - 1);
    return SVAM_OK;
}

typedef struct bsp {
    svam__vec nodes; /* bnode */
    svam__vec polys; /* lpoly */
    svam__vec fe;    /* csg_fe */
    svam__vec stack; /* int32 */
    svam__vec sig;   /* int */
    svam__vec cross; /* int32 */
    svam__vec order; /* uint64 key<<32 | candidate */
} bsp;

typedef struct bnode {
    int32_t plane; /* split plane index, -1 for a leaf */
    int32_t neg, pos, poly;
} bnode;

typedef struct lpoly {
    uint32_t off, n;
} lpoly;

static svam_status push_leaf(csg_state *S, bsp *B, uint32_t off, uint32_t n, int32_t *node)
{
    lpoly lp;
    bnode nd;
    lp.off = off;
    lp.n = n;
    if (svam__vec_push(S->ctx, &B->polys, &lp, 1) != SVAM_OK)
        return svam__nomem(S->ctx, "csg bsp");
    nd.plane = -1;
    nd.neg = nd.pos = -1;
    nd.poly = (int32_t)(B->polys.len - 1);
    if (svam__vec_push(S->ctx, &B->nodes, &nd, 1) != SVAM_OK)
        return svam__nomem(S->ctx, "csg bsp");
    *node = (int32_t)(B->nodes.len - 1);
    return SVAM_OK;
}

/* Append one side (dir = +1: h >= 0 part, -1: h <= 0 part) of polygon P split by h. */
static svam_status split_side(csg_state *S, bsp *B, uint32_t off, uint32_t n, int32_t h,
                              int dir, uint32_t *noff, uint32_t *nn)
{
    const int *sg = (const int *)B->sig.data;
    const int32_t *cr = (const int32_t *)B->cross.data;
    uint32_t i, start = (uint32_t)B->fe.len;
    for (i = 0; i < n; i++) {
        uint32_t prev = (i + n - 1) % n;
        csg_fe in = SVAM__VEC_AT(&B->fe, csg_fe, off + i), o;
        if (!(dir * sg[prev] > 0 || dir * sg[i] > 0))
            continue;
        o.ref = in.ref;
        if (dir * sg[i] > 0) {
            o.vid = in.vid;
            if (svam__vec_push(S->ctx, &B->fe, &o, 1) != SVAM_OK)
                return svam__nomem(S->ctx, "csg bsp");
        } else {
            uint32_t a = (i + 1) % n, ap;
            o.vid = sg[i] == 0 ? in.vid : cr[i];
            if (svam__vec_push(S->ctx, &B->fe, &o, 1) != SVAM_OK)
                return svam__nomem(S->ctx, "csg bsp");
            while (!(dir * sg[(a + n - 1) % n] > 0 || dir * sg[a] > 0))
                a = (a + 1) % n;
            ap = (a + n - 1) % n;
            o.ref = 2 * h + (dir > 0 ? 1 : 0);
            o.vid = sg[ap] == 0 ? SVAM__VEC_AT(&B->fe, csg_fe, off + ap).vid : cr[a];
            if (svam__vec_push(S->ctx, &B->fe, &o, 1) != SVAM_OK)
                return svam__nomem(S->ctx, "csg bsp");
        }
    }
    *noff = start;
    *nn = (uint32_t)B->fe.len - start;
    return SVAM_OK;
}

/* Split leaf node nd by plane h if its polygon straddles h. */
/* Sign of q at a temporary vertex, computing its exact coordinates at most once. */
static int side_tmp(const svam__vtx *v, const svam__plane *pl, svam__hom *h, int *have,
                    const svam__plane *q)
{
    int s = svam__side_filter(v, q);
    if (s)
        return s;
    if (!*have) {
        svam__vtx_exact(v, pl, h);
        *have = 1;
    }
    return svam__side_hom(h, q);
}

/* Does the chord of polygon P on plane h meet the triangle bounded (inside <= 0) by the
 * oriented edge planes sedge[3] that lies on h? Exact; sig holds P's vertex signs. */
static int chord_meets(const csg_state *S, const bsp *B, lpoly P, int32_t sup, int32_t h,
                       const int32_t *sedge)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    const int *sg = (const int *)B->sig.data;
    svam__vtx c[5];
    svam__hom hc[5];
    int have[5] = {0, 0, 0, 0, 0};
    svam__plane E[3];
    int nc = 0, nend, j, k;
    uint32_t i;
    for (i = 0; i < P.n && nc < 2; i++) {
        uint32_t prev = (i + P.n - 1) % P.n;
        const csg_fe *fe = (const csg_fe *)B->fe.data + P.off;
        if (sg[i] == 0)
            c[nc++] = SVAM__VEC_AT(&S->verts, svam__vtx, fe[i].vid);
        else if (sg[prev] * sg[i] < 0 && !svam__vtx_make(&c[nc++], pl, sup, fe[i].ref >> 1, h))
            return 1;
    }
    if (nc < 2)
        return 1;
    for (j = 0; j < 3; j++) {
        E[j] = pl[sedge[j] >> 1];
        if (sedge[j] & 1) {
            E[j].a = -E[j].a;
            E[j].b = -E[j].b;
            E[j].c = -E[j].c;
            E[j].d = -E[j].d;
        }
    }
    nend = nc;
    for (j = 0; j < 3; j++) {
        int s0 = side_tmp(&c[0], pl, &hc[0], &have[0], &E[j]);
        int s1 = side_tmp(&c[1], pl, &hc[1], &have[1], &E[j]);
        if (s0 > 0 && s1 > 0)
            return 0; /* the whole chord is outside one edge */
        if (s0 * s1 < 0 && !svam__vtx_make(&c[nc++], pl, sup, h, sedge[j] >> 1))
            return 1;
    }
    for (k = 0; k < nc; k++) {
        int in = 1;
        for (j = 0; j < 3 && in; j++)
            if (side_tmp(&c[k], pl, &hc[k], &have[k], &E[j]) > 0)
                in = 0;
        if (in)
            return 1;
    }
    (void)nend;
    return 0;
}

static svam_status split_leaf(csg_state *S, bsp *B, int32_t nd, int32_t sup, int32_t h,
                              const int32_t *sedge)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    lpoly P = SVAM__VEC_AT(&B->polys, lpoly, SVAM__VEC_AT(&B->nodes, bnode, nd).poly);
    uint32_t i, noff, nn, poff, pn;
    int npos = 0, nneg = 0;
    int32_t cneg = -1, cpos = -1;
    svam_status st;
    B->sig.len = 0;
    B->cross.len = 0;
    if (svam__vec_push(S->ctx, &B->sig, NULL, P.n) || svam__vec_push(S->ctx, &B->cross, NULL, P.n))
        return svam__nomem(S->ctx, "csg bsp");
    for (i = 0; i < P.n; i++) {
        int32_t vid = SVAM__VEC_AT(&B->fe, csg_fe, P.off + i).vid;
        int s = svam__csg_side(S, (uint32_t)vid, &pl[h]);
        if (s == -2)
            return SVAM_E_NOMEM;
        SVAM__VEC_AT(&B->sig, int, i) = s;
        npos += s > 0;
        nneg += s < 0;
    }
    if (!npos || !nneg)
        return SVAM_OK;
    if (sedge && !chord_meets(S, B, P, sup, h, sedge))
        return SVAM_OK; /* h crosses P but its triangle does not reach into P */
    for (i = 0; i < P.n; i++) {
        uint32_t prev = (i + P.n - 1) % P.n;
        int a = SVAM__VEC_AT(&B->sig, int, prev), b = SVAM__VEC_AT(&B->sig, int, i);
        if (a * b < 0) {
            int32_t ref = SVAM__VEC_AT(&B->fe, csg_fe, P.off + i).ref, id = -1;
            st = new_vertex(S, sup, ref >> 1, h, &id);
            if (st)
                return st;
            SVAM__VEC_AT(&B->cross, int32_t, i) = id;
        }
    }
    st = split_side(S, B, P.off, P.n, h, -1, &noff, &nn);
    if (!st)
        st = split_side(S, B, P.off, P.n, h, 1, &poff, &pn);
    if (!st)
        st = push_leaf(S, B, noff, nn, &cneg);
    if (!st)
        st = push_leaf(S, B, poff, pn, &cpos);
    if (st)
        return st;
    SVAM__VEC_AT(&B->nodes, bnode, nd).plane = h;
    SVAM__VEC_AT(&B->nodes, bnode, nd).neg = cneg;
    SVAM__VEC_AT(&B->nodes, bnode, nd).pos = cpos;
    SVAM__VEC_AT(&B->nodes, bnode, nd).poly = -1;
    return SVAM_OK;
}

/* Insert plane h, belonging to other-mesh triangle with corners q[3], into the BSP. */
static svam_status insert_plane(csg_state *S, bsp *B, int32_t sup, int32_t h,
                                const int64_t *const q[3], const int32_t *sedge)
{
    const svam__plane *pl;
    svam_status st;
    int32_t root = 0;
    B->stack.len = 0;
    if (svam__vec_push(S->ctx, &B->stack, &root, 1))
        return svam__nomem(S->ctx, "csg bsp");
    while (B->stack.len) {
        int32_t nd = SVAM__VEC_AT(&B->stack, int32_t, --B->stack.len);
        bnode N = SVAM__VEC_AT(&B->nodes, bnode, nd);
        if (N.plane < 0) {
            st = split_leaf(S, B, nd, sup, h, sedge);
            if (st)
                return st;
        } else {
            int gneg = 0, gpos = 0, j;
            pl = (const svam__plane *)S->planes.data;
            for (j = 0; j < 3; j++) {
                int64_t v = svam__csg_plane_at(&pl[N.plane], q[j]);
                gneg |= v < 0;
                gpos |= v > 0;
            }
            if (gneg && svam__vec_push(S->ctx, &B->stack, &N.neg, 1))
                return svam__nomem(S->ctx, "csg bsp");
            if (gpos && svam__vec_push(S->ctx, &B->stack, &N.pos, 1))
                return svam__nomem(S->ctx, "csg bsp");
        }
    }
    return SVAM_OK;
}

static uint64_t mix64(uint64_t x)
{
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    x ^= x >> 33;
    return x;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Fragments of triangle t of mesh mi, appended to S->frags. */
static svam_status process_triangle(csg_state *S, bsp *B, int mi, uint32_t t)
{
    csg_mesh *M = &S->m[mi];
    const uint32_t *cl = S->cand[mi] + S->coff[mi][t];
    const uint32_t *sl = S->scand[mi] + S->soff[mi][t];
    uint32_t nc = S->coff[mi][t + 1] - S->coff[mi][t], c, i;
    uint32_t ns = S->soff[mi][t + 1] - S->soff[mi][t];
    int32_t sup = M->sup[t], root;
    svam_status st;
    int j;
    if (sup < 0)
        return SVAM_OK;
    if (nc + ns == 0) {
        /* nothing reaches it: the whole triangle is one fragment, its edges implicit */
        csg_frag f;
        f.off = CSG_WHOLE;
        f.n = 3;
        f.tri = t;
        f.mesh = (uint8_t)mi;
        f.keep = 0;
        if (S->frags.len < S->frags.cap) /* reserved */
            SVAM__VEC_AT(&S->frags, csg_frag, S->frags.len++) = f;
        else if (svam__vec_push(S->ctx, &S->frags, &f, 1))
            return svam__nomem(S->ctx, "csg fragments");
        return SVAM_OK;
    }
    B->nodes.len = B->polys.len = B->fe.len = B->order.len = 0;
    for (j = 0; j < 3; j++) {
        csg_fe f;
        f.ref = M->bnd[3 * t + j];
        f.vid = (int32_t)S->vmap[S->vbase[mi] + M->T[3 * t + j]];
        if (svam__vec_push(S->ctx, &B->fe, &f, 1))
            return svam__nomem(S->ctx, "csg bsp");
    }
    st = push_leaf(S, B, 0, 3, &root);
    if (st)
        return st;
    /* prune candidates exactly, then insert in a fixed pseudo-random order; candidates
       of the other mesh first in the list, then those of t's own mesh */
    for (c = 0; c < nc + ns; c++) {
        int om = c < nc ? 1 - mi : mi;
        uint32_t s = c < nc ? cl[c] : sl[c - nc];
        const csg_mesh *X = &S->m[om];
        const int64_t *q[3];
        const svam__plane *pl = (const svam__plane *)S->planes.data;
        uint64_t key;
        if (om == mi && s == t)
            continue;
        if (!reaches(S, mi, t, om, s))
            continue;
        for (j = 0; j < 3; j++)
            q[j] = X->P + 3 * X->T[3 * s + j];
        /* s entirely outside one of t's edge planes: it meets t at most on t's boundary */
        {
            int out = 0, e;
            for (e = 0; e < 3 && !out; e++) {
                svam__plane E;
                int allge = 1;
                svam__csg_oriented(&E, pl, M->bnd[3 * t + e]);
                for (j = 0; j < 3; j++)
                    if (svam__csg_plane_at(&E, q[j]) < 0)
                        allge = 0;
                out = allge;
            }
            if (out)
                continue;
        }
        key = (mix64(((uint64_t)s << 32) ^ t ^ ((uint64_t)mi << 63) ^ ((uint64_t)om << 62)) &
               ~0xffffffffULL) | s | ((uint64_t)om << 31);
        if (svam__vec_push(S->ctx, &B->order, &key, 1))
            return svam__nomem(S->ctx, "csg bsp");
    }
    if (B->order.len > 1)
        qsort(B->order.data, B->order.len, sizeof(uint64_t), cmp_u64);
    for (c = 0; c < B->order.len; c++) {
        uint64_t kc = SVAM__VEC_AT(&B->order, uint64_t, c);
        uint32_t s = (uint32_t)(kc & 0x7fffffffu);
        const csg_mesh *O = &S->m[(kc >> 31) & 1];
        const int64_t *q[3];
        const svam__plane *pl = (const svam__plane *)S->planes.data;
        int coplanar = 1;
        for (j = 0; j < 3; j++) {
            q[j] = O->P + 3 * O->T[3 * s + j];
            if (svam__csg_plane_at(&pl[sup], q[j]) != 0)
                coplanar = 0;
        }
        if (coplanar) {
            M->cop[t] = 1;
            for (j = 0; j < 3; j++) {
                st = insert_plane(S, B, sup, O->bnd[3 * s + j] >> 1, q, NULL);
                if (st)
                    return st;
            }
        } else {
            st = insert_plane(S, B, sup, O->sup[s], q, O->bnd + 3 * s);
            if (st)
                return st;
        }
    }
    /* leaves become fragments */
    for (i = 0; i < B->nodes.len; i++) {
        bnode N = SVAM__VEC_AT(&B->nodes, bnode, i);
        lpoly P;
        csg_frag f;
        if (N.plane >= 0)
            continue;
        P = SVAM__VEC_AT(&B->polys, lpoly, N.poly);
        f.off = (uint32_t)S->fes.len;
        f.n = P.n;
        f.tri = t;
        f.mesh = (uint8_t)mi;
        f.keep = 0;
        if (svam__vec_push(S->ctx, &S->fes, (const csg_fe *)B->fe.data + P.off, P.n) ||
            svam__vec_push(S->ctx, &S->frags, &f, 1))
            return svam__nomem(S->ctx, "csg fragments");
    }
    return SVAM_OK;
}

static svam_status split_all(csg_state *S)
{
    bsp B;
    svam_status st = SVAM_OK;
    int mi;
    uint32_t t;
    memset(&B, 0, sizeof B);
    svam__vec_init(&B.nodes, sizeof(bnode));
    svam__vec_init(&B.polys, sizeof(lpoly));
    svam__vec_init(&B.fe, sizeof(csg_fe));
    svam__vec_init(&B.stack, sizeof(int32_t));
    svam__vec_init(&B.sig, sizeof(int));
    svam__vec_init(&B.cross, sizeof(int32_t));
    svam__vec_init(&B.order, sizeof(uint64_t));
    {
        /* one fragment per untouched triangle (its edges implicit), a few per candidate
           of a touched one: an estimate reserved at once saves the copies of growth */
        size_t nt = S->m[0].nt + S->m[1].nt;
        size_t nc = S->coff[0][S->m[0].nt] + S->soff[0][S->m[0].nt] + S->soff[1][S->m[1].nt];
        if (svam__vec_reserve(S->ctx, &S->frags, nt + 2 * nc) ||
            svam__vec_reserve(S->ctx, &S->fes, 8 * nc))
            st = svam__nomem(S->ctx, "csg fragments");
    }
    for (mi = 0; mi < 2 && !st; mi++) {
        S->ffirst[mi] = (uint32_t)S->frags.len;
        for (t = 0; t < S->m[mi].nt && !st; t++) {
            st = process_triangle(S, &B, mi, t);
            if (!st && (t & 0x3fff) == 0x3fff)
                st = svam__progress(S->ctx, "csg", 0.1 + 0.4 * (mi + (double)t / S->m[mi].nt) / 2);
        }
    }
    S->ffirst[2] = (uint32_t)S->frags.len;
    svam__vec_free(S->ctx, &B.nodes);
    svam__vec_free(S->ctx, &B.polys);
    svam__vec_free(S->ctx, &B.fe);
    svam__vec_free(S->ctx, &B.stack);
    svam__vec_free(S->ctx, &B.sig);
    svam__vec_free(S->ctx, &B.cross);
    svam__vec_free(S->ctx, &B.order);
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

static void state_free(csg_state *S)
{
    int i;
    for (i = 0; i < 2; i++) {
        svam__free(S->ctx, S->m[i].P);
        svam__free(S->ctx, S->m[i].sup);
        svam__free(S->ctx, S->m[i].bnd);
        svam__free(S->ctx, S->m[i].cop);
        svam__free(S->ctx, S->m[i].box);
        svam__free(S->ctx, S->coff[i]);
        svam__free(S->ctx, S->cand[i]);
        svam__free(S->ctx, S->soff[i]);
        svam__free(S->ctx, S->scand[i]);
        svam__free(S->ctx, S->grid[i].off);
        svam__free(S->ctx, S->grid[i].item);
    }
    svam__free(S->ctx, S->vmap);
    svam__topo_free(S->ctx, &S->topo[0]);
    svam__topo_free(S->ctx, &S->topo[1]);
    svam__vec_free(S->ctx, &S->planes);
    svam__vec_free(S->ctx, &S->hslot);
    svam__vec_free(S->ctx, &S->hcache);
    svam__vec_free(S->ctx, &S->verts);
    svam__vec_free(S->ctx, &S->frags);
    svam__vec_free(S->ctx, &S->fes);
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
    st = svam__radix_sort_u64(S->ctx, key, val, n, UINT64_MAX >> 13);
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
        st = find_candidates(&S);
    if (!st)
        st = edge_planes(&S, 0);
    if (!st)
        st = edge_planes(&S, 1);
    if (!st)
        st = svam__progress(ctx, "csg", 0.1);
    if (!st)
        st = split_all(&S);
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
    if (opt && opt->struct_size < sizeof *opt)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "csg: options struct_size too small");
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
