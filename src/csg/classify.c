/* csg/classify.c — which fragments of the split triangles the Boolean keeps: winding
 * numbers of each input just in front of and behind a fragment, by exact ray casting.
 * Based on: ray-parity point classification with Simulation of Simplicity for rays that
 * meet edges or vertices (Edelsbrunner & Mücke 1990); rays bucketed in a uniform grid. */
#include "csg/csg_impl.h"
#include "geom/internal.h"
#include <math.h>
#include <stdlib.h>

/* ---- classification: exact ray casting ---------------------------------------------- */

svam_status svam__csg_build_ray_grid(csg_state *S, int mi)
{
    csg_mesh *M = &S->m[mi];
    csg_grid *G = &S->grid[mi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    size_t t, total = 0;
    int32_t lo[2] = {INT32_MAX, INT32_MAX}, hi[2] = {INT32_MIN, INT32_MIN};
    int pass, k;
    uint32_t n = 0;
    for (t = 0; t < M->nt; t++) {
        if (M->sup[t] < 0 || pl[M->sup[t]].a == 0.0)
            continue;
        n++;
        for (k = 0; k < 2; k++) {
            if (M->box[6 * t + 1 + k] - 1 < lo[k])
                lo[k] = M->box[6 * t + 1 + k] - 1;
            if (M->box[6 * t + 4 + k] + 1 > hi[k])
                hi[k] = M->box[6 * t + 4 + k] + 1;
        }
    }
    if (!n) {
        lo[0] = lo[1] = 0;
        hi[0] = hi[1] = 1;
    }
    {
        /* cells about the size of a typical (mean projected extent) triangle, so a ray
           meets few triangles per surface layer and a triangle covers few cells */
        double span = (double)(hi[0] - lo[0]) > (double)(hi[1] - lo[1]) ? (double)(hi[0] - lo[0])
                                                                        : (double)(hi[1] - lo[1]);
        double mean = 0.0, want;
        for (t = 0; t < M->nt; t++)
            if (M->sup[t] >= 0 && pl[M->sup[t]].a != 0.0)
                mean += (double)(M->box[6 * t + 4] - M->box[6 * t + 1]) +
                        (double)(M->box[6 * t + 5] - M->box[6 * t + 2]) + 2.0;
        mean = n ? mean / (2.0 * n) : span;
        want = span / (1.5 * mean);
        G->g = 1;
        while (G->g < want && G->g < 2048 && (size_t)G->g * G->g < 4 * (size_t)n + 16)
            G->g *= 2;
    }
    for (k = 0; k < 2; k++) {
        G->lo[k] = lo[k];
        G->cell[k] = ((double)hi[k] - lo[k] + 1.0) / G->g;
    }
    G->off = (uint32_t *)svam__calloc(S->ctx, (size_t)G->g * G->g + 1, sizeof(uint32_t));
    if (!G->off)
        return svam__nomem(S->ctx, "csg ray grid");
    for (pass = 0; pass < 2; pass++) {
        for (t = 0; t < M->nt; t++) {
            int c0[2], c1[2], a, b;
            if (M->sup[t] < 0 || pl[M->sup[t]].a == 0.0)
                continue;
            for (k = 0; k < 2; k++) { /* both >= 0 (lo is below every box): truncation floors */
                c0[k] = (int)((M->box[6 * t + 1 + k] - 1 - G->lo[k]) / G->cell[k]);
                c1[k] = (int)((M->box[6 * t + 4 + k] + 1 - G->lo[k]) / G->cell[k]);
                if (c0[k] < 0)
                    c0[k] = 0;
                if (c1[k] >= G->g)
                    c1[k] = G->g - 1;
            }
            for (a = c0[0]; a <= c1[0]; a++)
                for (b = c0[1]; b <= c1[1]; b++) {
                    size_t cell = (size_t)a * G->g + b;
                    if (pass == 0)
                        G->off[cell + 1]++;
                    else
                        G->item[G->off[cell]++] = (uint32_t)t;
                }
        }
        if (pass == 0) {
            for (t = 0; t < (size_t)G->g * G->g; t++)
                G->off[t + 1] += G->off[t];
            total = G->off[(size_t)G->g * G->g];
            G->item = (uint32_t *)svam__malloc_array(S->ctx, total ? total : 1, sizeof(uint32_t));
            if (!G->item)
                return svam__nomem(S->ctx, "csg ray grid");
        } else {
            for (t = (size_t)G->g * G->g; t > 0; t--)
                G->off[t] = G->off[t - 1];
            G->off[0] = 0;
        }
    }
    return SVAM_OK;
}

/* The symbolic ray origin: a vertex v0 of a fragment (edge 0 ends there, edge 1 starts;
 * an input vertex when there is one), moved into it along edge 0 then edge 1, then off
 * its plane by side·n (side = +1 front, -1 back), then by ε(e_y + ε e_z) perpendicular to
 * the ray direction +x. */
typedef struct ray {
    const svam__vtx *v;
    uint32_t vid;
    const svam__plane *S;
    svam__plane B0, B1; /* edges 0 and 1, oriented (the orientation cancels in s1, s2) */
    int s1, s2, side;
    double pt[3];
} ray;

static int sgn(double x)
{
    return (x > 0) - (x < 0);
}

/* Signs of q at the symbolic ray origin just in front of (out[0]) and just behind
 * (out[1]) the fragment; they differ only when q's plane contains the fragment near v. */
static void lex_sign2(csg_state *S, const ray *R, const svam__plane *q, int out[2])
{
    int s = svam__csg_side(S, R->vid, q);
    if (s == -2) {
        out[0] = out[1] = 0;
        return;
    }
    if (!s)
        s = R->s1 * svam__det3n_sign(q, R->S, &R->B0);
    if (!s)
        s = R->s2 * svam__det3n_sign(q, R->S, &R->B1);
    if (s) {
        out[0] = out[1] = s;
        return;
    }
    s = svam__dot_sign(q, R->S);
    if (s) {
        out[0] = s;
        out[1] = -s;
        return;
    }
    s = sgn(q->b);
    if (!s)
        s = sgn(q->c);
    out[0] = out[1] = s;
}

/* The plane through the edge from pa to pb of a triangle, parallel to the ray direction
 * +x (its projection onto (y, z)). */
static void edge_plane_x(const int64_t *pa, const int64_t *pb, svam__plane *q)
{
    q->a = 0.0;
    q->b = (double)(-(pb[2] - pa[2]));
    q->c = (double)(pb[1] - pa[1]);
    q->d = (double)(-((int64_t)q->b * pa[1] + (int64_t)q->c * pa[2]));
}

/* Is the ray origin certainly outside the (y, z) projection of triangle s (projected
 * orientation sx)? Decided on its approximate point pt (error below 1e-6 grid units, see
 * svam__vtx_point), with that error and the rounding of the evaluation as margin: then
 * the symbolically perturbed origin is outside too, and the triangle cannot be hit. */
static int clearly_outside(const csg_mesh *O, uint32_t s, const double pt[3], int sx)
{
    int j;
    for (j = 0; j < 3; j++) {
        svam__plane q;
        double val, err;
        edge_plane_x(O->P + 3 * O->T[3 * s + j], O->P + 3 * O->T[3 * s + (j + 1) % 3], &q);
        val = q.b * pt[1] + q.c * pt[2] + q.d;
        err = (fabs(q.b) + fabs(q.c)) * 1e-6 +
              1e-15 * (fabs(q.b * pt[1]) + fabs(q.c * pt[2]) + fabs(q.d));
        if (sx * val < -err)
            return 1;
    }
    return 0;
}

/* Winding numbers of mesh oi just in front of (w[0]) and behind (w[1]) the fragment,
 * by a ray along +x from the symbolically perturbed origin. */
static svam_status ray_winding(csg_state *S, const ray *R, int oi, int w[2])
{
    const csg_mesh *O = &S->m[oi];
    const csg_grid *G = &S->grid[oi];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    int a = (int)floor((R->pt[1] - G->lo[0]) / G->cell[0]);
    int b = (int)floor((R->pt[2] - G->lo[1]) / G->cell[1]);
    uint32_t i, i0, i1;
    w[0] = w[1] = 0;
    if (a < 0 || b < 0 || a >= G->g || b >= G->g)
        return SVAM_OK;
    i0 = G->off[(size_t)a * G->g + b];
    i1 = G->off[(size_t)a * G->g + b + 1];
    for (i = i0; i < i1; i++) {
        uint32_t s = G->item[i];
        const int32_t *bx = O->box + 6 * s;
        const svam__plane *ps;
        int sx, j, side, h[2], in[2] = {1, 1};
        if (R->pt[1] < bx[1] - 1 || R->pt[1] > bx[4] + 1 || R->pt[2] < bx[2] - 1 ||
            R->pt[2] > bx[5] + 1 || bx[3] + 1 < R->pt[0])
            continue;
        ps = &pl[O->sup[s]];
        sx = sgn(ps->a);
        if (clearly_outside(O, s, R->pt, sx))
            continue;
        lex_sign2(S, R, ps, h);
        if (h[0] == 0 || h[1] == 0)
            return S->oom ? SVAM_E_NOMEM : svam__fail(S->ctx, SVAM_E_INTERNAL, "csg: degenerate ray");
        in[0] = h[0] == -sx;
        in[1] = h[1] == -sx;
        for (j = 0; j < 3 && (in[0] || in[1]); j++) {
            const int64_t *pa = O->P + 3 * O->T[3 * s + j];
            const int64_t *pb = O->P + 3 * O->T[3 * s + (j + 1) % 3];
            svam__plane q;
            int o[2];
            edge_plane_x(pa, pb, &q);
            lex_sign2(S, R, &q, o);
            if (o[0] == 0)
                return S->oom ? SVAM_E_NOMEM : svam__fail(S->ctx, SVAM_E_INTERNAL, "csg: degenerate ray");
            for (side = 0; side < 2; side++)
                if (o[side] != sx)
                    in[side] = 0;
        }
        w[0] += in[0] ? sx : 0;
        w[1] += in[1] ? sx : 0;
    }
    return SVAM_OK;
}

static void make_ray(const csg_state *S, const csg_frag *f, int side, ray *R)
{
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    const csg_mesh *M = &S->m[f->mesh];
    uint32_t i = 0, k, vid;
    /* start at an input vertex when the fragment has one: its signs are plain integer
       arithmetic, while a constructed vertex on a plane needs its exact coordinates */
    vid = (uint32_t)svam__csg_fe(S, f, 0).vid;
    for (k = 0; k < f->n && vid >= S->norig; k++)
        if ((uint32_t)svam__csg_fe(S, f, k).vid < S->norig) {
            i = k;
            vid = (uint32_t)svam__csg_fe(S, f, k).vid;
        }
    R->v = &SVAM__VEC_AT(&S->verts, svam__vtx, vid);
    R->vid = vid;
    R->S = &pl[M->sup[f->tri]];
    svam__csg_fe_plane(S, f, i, &R->B0);
    svam__csg_fe_plane(S, f, (i + 1) % f->n, &R->B1);
    R->s1 = -svam__det3n_sign(&R->B1, R->S, &R->B0);
    R->s2 = -svam__det3n_sign(&R->B0, R->S, &R->B1);
    R->side = side;
    svam__vtx_point(R->v, pl, R->pt);
}

static int op_in(svam_csg_op op, int a, int b)
{
    switch (op) {
    case SVAM_CSG_UNION:
        return a || b;
    case SVAM_CSG_INTERSECTION:
        return a && b;
    default:
        return a && !b;
    }
}

/* Is fragment f inside triangle s of mesh ms, a triangle on f's support plane? The BSP of
 * f's triangle was split by the edge planes of every coplanar candidate that overlaps it,
 * so f lies wholly on one side of each: inside when no vertex is outside any. 1 yes,
 * 0 no, -1 out of memory. */
static int frag_inside(csg_state *S, const csg_frag *f, int ms, uint32_t s)
{
    const csg_mesh *O = &S->m[ms];
    const svam__plane *pl = (const svam__plane *)S->planes.data;
    const svam__plane *sup = &pl[S->m[f->mesh].sup[f->tri]];
    uint32_t i;
    int j;
    if (O->sup[s] < 0)
        return 0;
    for (j = 0; j < 3; j++)
        if (svam__csg_plane_at(sup, O->P + 3 * O->T[3 * s + j]) != 0)
            return 0;
    for (j = 0; j < 3; j++) {
        svam__plane E;
        svam__csg_oriented(&E, pl, O->bnd[3 * s + j]);
        for (i = 0; i < f->n; i++) {
            int side = svam__csg_side(S, (uint32_t)svam__csg_fe(S, f, i).vid, &E);
            if (side == -2)
                return -1;
            if (side > 0)
                return 0;
        }
    }
    return 1;
}

/* Does a triangle ordered before f's own (by mesh, then index) cover f? Snapping can put
 * several faces of one input (sheets closer than a step) or of both on one plane; the
 * fragments there all see the same winding numbers, and only the first triangle's copy
 * may bound the result. Coincident triangles are candidates of each other (coplanar
 * overlap reaches), so the lists of f's triangle name them all. 1 yes, 0 no, -1 out of
 * memory. */
static int covered_before(csg_state *S, const csg_frag *f)
{
    int mi = f->mesh, pass;
    if (!S->m[mi].cop[f->tri])
        return 0; /* no coplanar triangle reached into f's triangle */
    for (pass = 0; pass < 2; pass++) {
        int ms = pass ? mi : 0; /* pass 0: A's candidates of a fragment of B */
        const uint32_t *off = pass ? S->soff[mi] : S->coff[mi];
        const uint32_t *lst = pass ? S->scand[mi] : S->cand[mi];
        uint32_t c;
        if (!pass && mi == 0)
            continue;
        for (c = off[f->tri]; c < off[f->tri + 1]; c++) {
            int in;
            if (pass && lst[c] >= f->tri)
                continue;
            in = frag_inside(S, f, ms, lst[c]);
            if (in)
                return in;
        }
    }
    return 0;
}

/* Winding numbers of a fragment's own input near its triangle, kept for the next
 * fragments of the same triangle (they come in a row). */
typedef struct own_cache {
    uint32_t tri;
    int valid;
    int w[2];
} own_cache;

/* Winding numbers of A and B on both sides of the fragment decide it: it bounds the
 * result where the result's indicator differs across it. Each mesh's own faces are ray
 * cast too, so coincident faces inside one input (touching shells) and folds from
 * snapping are handled by the same rule. Where several fragments coincide, one copy is
 * kept: that of the first triangle covering the spot (A's before B's). memo (untouched
 * groups) caches the four winding numbers; own (a triangle no other of its input reaches
 * into, so its input's winding is the same at all its fragments) the own input's two. */

static svam_status classify_fragment(csg_state *S, csg_frag *f, int *memo, own_cache *own)
{
    int wa[2], wb[2], r[2], jumpa;
    ray R;
    svam_status st;
    if (memo && memo[0] != INT32_MIN) {
        wa[0] = memo[0];
        wa[1] = memo[1];
        wb[0] = memo[2];
        wb[1] = memo[3];
    } else {
        int *wown = f->mesh ? wb : wa, *woth = f->mesh ? wa : wb;
        make_ray(S, f, 1, &R);
        st = ray_winding(S, &R, 1 - f->mesh, woth);
        if (!st && own && own->valid && own->tri == f->tri) {
            wown[0] = own->w[0];
            wown[1] = own->w[1];
        } else if (!st) {
            st = ray_winding(S, &R, f->mesh, wown);
            if (!st && own) {
                own->tri = f->tri;
                own->valid = 1;
                own->w[0] = wown[0];
                own->w[1] = wown[1];
            }
        }
        if (st)
            return st;
        if (memo) {
            memo[0] = wa[0];
            memo[1] = wa[1];
            memo[2] = wb[0];
            memo[3] = wb[1];
        }
    }
    jumpa = wa[1] - wa[0];
    if (f->mesh == 1 && jumpa != 0) {
        f->keep = 0; /* on a face of A (the quick case of covered_before) */
        return SVAM_OK;
    }
    /* index 1: just behind the fragment, 0: just in front */
    r[0] = op_in(S->op, wa[0] > 0, wb[0] > 0);
    r[1] = op_in(S->op, wa[1] > 0, wb[1] > 0);
    f->keep = (int8_t)(r[1] && !r[0] ? 1 : (!r[1] && r[0] ? -1 : 0));
    if (f->keep) {
        int cov = covered_before(S, f);
        if (cov < 0)
            return SVAM_E_NOMEM;
        if (cov)
            f->keep = 0;
    }
    return SVAM_OK;
}

/* *out (#norig, 1 per snapped input vertex record): the record holds input vertices of
 * mesh mi at different positions (snapping merged them). An input edge with such an end
 * may be shared after snapping with triangles that are not its neighbours in the input
 * (two sheets closer than a step meeting along it): the winding numbers on either side
 * of it then need not agree. */
static svam_status snap_merged_vertices(csg_state *S, int mi, uint8_t **out)
{
    const uint32_t *vm = S->vmap + S->vbase[mi], *wid = S->topo[mi].vid;
    uint32_t *owner = (uint32_t *)svam__malloc_array(S->ctx, S->norig ? S->norig : 1, sizeof(uint32_t));
    uint8_t *merged = (uint8_t *)svam__calloc(S->ctx, S->norig ? S->norig : 1, 1);
    size_t v;
    *out = merged;
    if (!owner || !merged) {
        svam__free(S->ctx, owner);
        return svam__nomem(S->ctx, "csg classification");
    }
    for (v = 0; v < S->norig; v++)
        owner[v] = UINT32_MAX;
    for (v = 0; v < S->m[mi].nv; v++) {
        uint32_t r = vm[v];
        if (owner[r] == UINT32_MAX)
            owner[r] = wid[v];
        else if (owner[r] != wid[v])
            merged[r] = 1;
    }
    svam__free(S->ctx, owner);
    return SVAM_OK;
}

/* Triangles no candidate touches are whole fragments; edge-connected groups of them
 * share one classification (one ray per group), except across an edge that snapping
 * may have joined to other triangles (snap_merged_vertices). */
svam_status svam__csg_classify_all(csg_state *S)
{
    int mi;
    svam_status st = SVAM_OK;
    for (mi = 0; mi < 2 && !st; mi++) {
        csg_mesh *M = &S->m[mi];
        const svam__topo *tpp = &S->topo[mi];
        svam__uf uf;
        svam__vec memo; /* int ×4 per group of untouched triangles */
        uint32_t *fof = NULL;
        uint8_t *untouched = NULL, *merged = NULL;
        uint32_t f, e;
        own_cache own;
        own.valid = 0;
        own.tri = 0;
        svam__vec_init(&memo, 4 * sizeof(int));
        memset(&uf, 0, sizeof uf);
        st = svam__uf_init(S->ctx, &uf, M->nt ? M->nt : 1);
        if (!st) {
            fof = (uint32_t *)svam__malloc_array(S->ctx, M->nt ? M->nt : 1, sizeof(uint32_t));
            untouched = (uint8_t *)svam__calloc(S->ctx, M->nt ? M->nt : 1, 1);
            if (!fof || !untouched)
                st = svam__nomem(S->ctx, "csg classification");
        }
        if (!st) {
            uint32_t t;
            for (t = 0; t < M->nt; t++)
                fof[t] = UINT32_MAX;
            for (f = S->ffirst[mi]; f < S->ffirst[mi + 1]; f++) {
                csg_frag *fr = &SVAM__VEC_AT(&S->frags, csg_frag, f);
                fof[fr->tri] = fof[fr->tri] == UINT32_MAX ? f : UINT32_MAX - 1;
            }
            for (t = 0; t < M->nt; t++)
                untouched[t] = fof[t] < UINT32_MAX - 1 && S->coff[mi][t + 1] == S->coff[mi][t] &&
                               S->soff[mi][t + 1] == S->soff[mi][t];
            st = snap_merged_vertices(S, mi, &merged);
            for (e = 0; e < tpp->ne && !st; e++) {
                uint32_t h0 = tpp->he[tpp->edge[e]], k;
                const uint32_t *vm = S->vmap + S->vbase[mi];
                if (merged[vm[M->T[h0]]] || merged[vm[M->T[3 * (h0 / 3) + (h0 % 3 + 1) % 3]]])
                    continue; /* snapping may have put other triangles on this edge */
                for (k = tpp->edge[e] + 1; k < tpp->edge[e + 1]; k++) {
                    uint32_t h1 = tpp->he[k];
                    if (untouched[h0 / 3] && untouched[h1 / 3])
                        svam__uf_union(&uf, h0 / 3, h1 / 3);
                }
            }
            /* fof from here: a group root's slot in memo */
            for (t = 0; t < M->nt; t++)
                fof[t] = UINT32_MAX;
            for (f = S->ffirst[mi]; f < S->ffirst[mi + 1] && !st; f++) {
                csg_frag *fr = &SVAM__VEC_AT(&S->frags, csg_frag, f);
                if (untouched[fr->tri]) {
                    uint32_t r = svam__uf_find(&uf, fr->tri);
                    if (fof[r] == UINT32_MAX) {
                        int fresh[4] = {INT32_MIN, 0, 0, 0};
                        fof[r] = (uint32_t)memo.len;
                        if (svam__vec_push(S->ctx, &memo, fresh, 1)) {
                            st = svam__nomem(S->ctx, "csg classification");
                            break;
                        }
                    }
                    st = classify_fragment(S, fr, (int *)memo.data + 4 * (size_t)fof[r], NULL);
                } else { /* no triangle of its own input reaches in: its winding is one */
                    st = classify_fragment(S, fr, NULL,
                                           S->soff[mi][fr->tri + 1] == S->soff[mi][fr->tri] ? &own : NULL);
                }
                if (!st && (f & 0xfff) == 0xfff)
                    st = svam__progress(S->ctx, "csg", 0.5 + 0.2 * (double)f / S->frags.len);
            }
        }
        svam__vec_free(S->ctx, &memo);
        svam__free(S->ctx, fof);
        svam__free(S->ctx, untouched);
        svam__free(S->ctx, merged);
        svam__uf_free(S->ctx, &uf);
    }
    return st;
}

