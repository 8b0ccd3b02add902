/* layers/build.c — the layers driver: classify vertices, walk the tets once (band volumes,
 * level polygons, clipped boundary faces), then clean and assemble both material meshes.
 * Based on: interval volumes (Nielson & Sung 1997); exact per-tet band volumes
 * (docs/design.md §5) accumulated with Neumaier's compensated summation. */
#include "layers/internal.h"
#include <math.h>

typedef struct ksum {
    double s, c;
} ksum;

static void ksum_add(ksum *k, double x)
{
    double t = k->s + x;
    if (fabs(k->s) >= fabs(x))
        k->c += (k->s - t) + x;
    else
        k->c += (x - t) + k->s;
    k->s = t;
}

typedef struct builder {
    svam__lx x;
    const uint8_t *dom;
    const uint32_t *nb;
    ksum *band;
    ksum domain;
    double *width;        /* #nbands: band width in u (first/last: to u_min/u_max) */
    double *thick_max;    /* #nbands: largest local thickness width/|∇u| */
    double *thick_sum;    /* #nbands: Σ volume·thickness over non-flat tets */
    double *thick_vol;    /* #nbands: Σ volume over non-flat tets */
    svam__vec bfaces;     /* svam__ltri: the domain boundary, by mesh vertex ids */
} builder;

/* Volume and |∇u| of tet t: ∇u = Σ_i (u_i − u_0) (e_j × e_k) / det, (i, j, k) cyclic. */
static double tet_volume_grad(const svam__lx *x, uint32_t t, double *gnorm)
{
    const uint32_t *q = x->m->T + 4 * (size_t)t;
    const double *a = x->m->V + 3 * (size_t)q[0];
    double e[3][3], cr[3][3], du[3], g[3], det;
    int i, k;
    for (i = 0; i < 3; i++) {
        const double *p = x->m->V + 3 * (size_t)q[i + 1];
        for (k = 0; k < 3; k++)
            e[i][k] = p[k] - a[k];
        du[i] = x->u[q[i + 1]] - x->u[q[0]];
    }
    for (i = 0; i < 3; i++) {
        const double *y = e[(i + 1) % 3], *z = e[(i + 2) % 3];
        cr[i][0] = y[1] * z[2] - y[2] * z[1];
        cr[i][1] = y[2] * z[0] - y[0] * z[2];
        cr[i][2] = y[0] * z[1] - y[1] * z[0];
    }
    det = e[0][0] * cr[0][0] + e[0][1] * cr[0][1] + e[0][2] * cr[0][2];
    for (k = 0; k < 3; k++)
        g[k] = du[0] * cr[0][k] + du[1] * cr[1][k] + du[2] * cr[2][k];
    *gnorm = det != 0 ? sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) / fabs(det) : 0.0;
    return det / 6.0;
}

/* Volume v of band j in a tet with gradient norm g. */
static void add_band(builder *b, uint32_t j, double v, double g)
{
    ksum_add(&b->band[j], v);
    if (g > 0 && v > 0) {
        double h = b->width[j] / g;
        b->thick_max[j] = h > b->thick_max[j] ? h : b->thick_max[j];
        b->thick_sum[j] += v * h;
        b->thick_vol[j] += v;
    }
}

static int face_on_boundary(const builder *b, uint32_t t, int i)
{
    uint32_t o = b->nb[4 * (size_t)t + (size_t)i];
    return o == SVAM_LAYERS_NO_TET || (b->dom && !b->dom[o]);
}

static svam_status do_tet(builder *b, uint32_t t)
{
    svam__lx *x = &b->x;
    const uint32_t *q = x->m->T + 4 * (size_t)t;
    uint32_t c[4], lo, hi, k;
    double g, vol = tet_volume_grad(x, t, &g), f[4], prev = 0.0;
    svam_status st = SVAM_OK;
    int i;
    for (i = 0; i < 4; i++)
        c[i] = x->cls[q[i]];
    lo = hi = c[0];
    for (i = 1; i < 4; i++) {
        lo = c[i] < lo ? c[i] : lo;
        hi = c[i] > hi ? c[i] : hi;
    }
    ksum_add(&b->domain, vol);
    if (lo == hi) {
        add_band(b, lo, vol, g);
    } else {
        for (i = 0; i < 4; i++)
            f[i] = x->u[q[i]];
        for (k = lo; k < hi && !st; k++) {
            uint32_t p[4];
            int n;
            double fr = svam_layers_fraction_below(f, x->lev[k]);
            add_band(b, k, vol * (fr - prev), g);
            prev = fr;
            st = svam__lx_level_polygon(x, t, c, k, p, &n);
            if (!st) /* below side: normal towards increasing u is outward */
                st = svam__lx_emit(x, (int)(k & 1u), p, n, 0, t, (int32_t)k);
            if (!st)
                st = svam__lx_emit(x, (int)((k + 1) & 1u), p, n, 1, t, (int32_t)k);
        }
        add_band(b, hi, vol * (1.0 - prev), g);
    }
    for (i = 0; i < 4 && !st; i++)
        if (face_on_boundary(b, t, i)) {
            svam__ltri f;
            svam__lx_face_vertices(x, t, i, f.v);
            f.tet = t;
            f.level = SVAM_LAYERS_FACE_CODE(i);
            st = svam__vec_push(x->ctx, &b->bfaces, &f, 1);
            if (!st)
                st = svam__lx_clip_face(x, t, i, c);
        }
    return st;
}

static svam_status walk_tets(builder *b)
{
    size_t t, nt = b->x.m->nt;
    svam_status st = SVAM_OK;
    for (t = 0; t < nt && !st; t++) {
        if ((t & 0xFFFFu) == 0 &&
            (st = svam__progress(b->x.ctx, "layers", 0.9 * (double)t / (double)nt)))
            break;
        if (!b->dom || b->dom[t])
            st = do_tet(b, (uint32_t)t);
    }
    return st;
}

static svam_status finish(builder *b, svam_layers_result *r)
{
    svam_ctx *ctx = b->x.ctx;
    svam_status st = SVAM_OK;
    int k;
    ksum mat[2] = {{0, 0}, {0, 0}};
    size_t j;
    int simple = 0;
    /* Without ties and with a manifold domain boundary the surfaces are manifold by
     * construction: only then is the edge pairing skipped. */
    if (!b->x.collapsed)
        st = svam__layers_is_manifold(ctx, &b->bfaces, b->x.m->nv, &simple);
    svam__vec_free(ctx, &b->bfaces);
    for (k = 0; k < 2 && !st; k++)
        if (b->x.collapsed)
            st = svam__layers_cancel_pairs(ctx, &b->x.pts, &b->x.tris[k]);
    for (k = 0; k < 2 && !st; k++)
        st = svam__layers_assemble(ctx, &b->x.pts, &b->x.tris[k], !simple, &r->material[k],
                                   &r->tri_tet[k], &r->tri_level[k]);
    if (st)
        return st;
    r->band_volume = (double *)svam__malloc_array(ctx, r->nbands, sizeof(double));
    r->band_thickness_max = (double *)svam__malloc_array(ctx, r->nbands, sizeof(double));
    r->band_thickness_mean = (double *)svam__malloc_array(ctx, r->nbands, sizeof(double));
    if (!r->band_volume || !r->band_thickness_max || !r->band_thickness_mean)
        return svam__nomem(ctx, "band volumes");
    for (j = 0; j < r->nbands; j++) {
        r->band_thickness_max[j] = b->thick_max[j];
        r->band_thickness_mean[j] = b->thick_vol[j] > 0 ? b->thick_sum[j] / b->thick_vol[j] : 0;
        r->band_volume[j] = b->band[j].s + b->band[j].c;
        ksum_add(&mat[j & 1], b->band[j].s);
        ksum_add(&mat[j & 1], b->band[j].c);
    }
    r->volume[0] = mat[0].s + mat[0].c;
    r->volume[1] = mat[1].s + mat[1].c;
    r->domain_volume = b->domain.s + b->domain.c;
    return SVAM_OK;
}

static svam_status run(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                       const svam_layers_options *opt, svam_layers_result *r)
{
    builder b;
    uint32_t *cls = NULL, *own_nb = NULL;
    double *cleared = NULL;
    svam_status st;
    memset(&b, 0, sizeof b);
    b.x.ctx = ctx;
    svam__vec_init(&b.bfaces, sizeof(svam__ltri));
    st = svam__layers_levels(ctx, opt, &r->levels, &r->nlevels);
    if (st)
        return st;
    r->nbands = r->nlevels + 1;
    st = svam__layers_classify(ctx, m, u, r->levels, r->nlevels, &cls);
    if (!st && opt->level_clearance > 0)
        st = svam__layers_clear_levels(ctx, m, u, r->levels, r->nlevels, cls,
                                       opt->level_clearance, &cleared, &r->values_cleared);
    if (!st && cleared)
        u = cleared;
    if (!st && !opt->neighbors)
        st = svam_layers_tet_neighbors(ctx, m, &own_nb);
    if (!st) {
        b.band = (ksum *)svam__calloc(ctx, r->nbands, sizeof *b.band);
        b.width = (double *)svam__calloc(ctx, 4 * r->nbands, sizeof(double));
        if (!b.band || !b.width)
            st = svam__nomem(ctx, "band sums");
    }
    if (!st) {
        size_t j;
        b.thick_max = b.width + r->nbands;
        b.thick_sum = b.width + 2 * r->nbands;
        b.thick_vol = b.width + 3 * r->nbands;
        for (j = 0; j < r->nbands; j++)
            b.width[j] = (j < r->nlevels ? r->levels[j] : opt->u_max) -
                         (j > 0 ? r->levels[j - 1] : opt->u_min);
    }
    if (!st)
        st = svam__lx_init(&b.x, ctx, m, u);
    if (!st) {
        b.x.lev = r->levels;
        b.x.nlev = r->nlevels;
        b.x.cls = cls;
        b.dom = opt->tet_in_domain;
        b.nb = opt->neighbors ? opt->neighbors : own_nb;
        st = walk_tets(&b);
    }
    svam__free(ctx, cls);
    svam__free(ctx, own_nb);
    if (!st) {
        svam__free(ctx, b.x.pts.vmap); /* not needed any more: shrink the peak */
        b.x.pts.vmap = NULL;
        svam__vec_free(ctx, &b.x.pts.nodes);
        st = finish(&b, r);
    }
    svam__lx_free(&b.x);
    svam__vec_free(ctx, &b.bfaces);
    svam__free(ctx, b.band);
    svam__free(ctx, b.width);
    svam__free(ctx, cleared);
    if (!st)
        st = svam__progress(ctx, "layers", 1.0);
    return st;
}

/* A caller's neighbour table must at least index existing tets. */
static svam_status check_neighbors(svam_ctx *ctx, const svam_tetmesh *m, const uint32_t *nb)
{
    size_t i;
    for (i = 0; i < 4 * m->nt; i++)
        if (nb[i] != SVAM_LAYERS_NO_TET && nb[i] >= m->nt)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: neighbour %zu of tet %zu is %u, "
                              "only %zu tets", i % 4, i / 4, nb[i], m->nt);
    return SVAM_OK;
}

svam_status svam_layers_build(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                              const svam_layers_options *opt, svam_layers_result *out)
{
    svam_layers_options def;
    svam_status st;
    memset(out, 0, sizeof *out);
    if (!opt) {
        svam_layers_options_init(&def);
        opt = &def;
    } else if (svam__options_check(ctx, opt, sizeof *opt, "svam_layers_options")) {
        return SVAM_E_INVALID_ARG;
    }
    st = svam__layers_check_input(ctx, m, u);
    if (!st && !(opt->level_clearance >= 0 && isfinite(opt->level_clearance)))
        st = svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: level_clearance %g must be a finite "
                        "length >= 0", opt->level_clearance);
    if (!st && m->nt > UINT32_MAX / 4)
        st = svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: %zu tets exceed 32-bit ids", m->nt);
    if (!st && opt->neighbors)
        st = check_neighbors(ctx, m, opt->neighbors);
    if (!st)
        st = run(ctx, m, u, opt, out);
    if (st)
        svam_layers_result_free(ctx, out);
    return st;
}

void svam_layers_result_free(svam_ctx *ctx, svam_layers_result *r)
{
    int k;
    if (!r)
        return;
    for (k = 0; k < 2; k++) {
        svam_mesh_free(ctx, &r->material[k]);
        svam__free(ctx, r->tri_tet[k]);
        svam__free(ctx, r->tri_level[k]);
    }
    svam__free(ctx, r->levels);
    svam__free(ctx, r->band_volume);
    svam__free(ctx, r->band_thickness_max);
    svam__free(ctx, r->band_thickness_mean);
    memset(r, 0, sizeof *r);
}

svam_status svam_layers_isosurface(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                   double level, const uint8_t *tet_in_domain, svam_mesh *out)
{
    svam__lx x;
    uint32_t *cls = NULL;
    size_t t;
    svam_status st;
    memset(out, 0, sizeof *out);
    if (!isfinite(level))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: isosurface level is not finite");
    st = svam__layers_check_input(ctx, m, u);
    if (!st)
        st = svam__layers_classify(ctx, m, u, &level, 1, &cls);
    if (st)
        return st;
    st = svam__lx_init(&x, ctx, m, u);
    x.lev = &level;
    x.nlev = 1;
    x.cls = cls;
    for (t = 0; t < m->nt && !st; t++) {
        const uint32_t *q = m->T + 4 * t;
        uint32_t c[4], p[4];
        int n, i, above = 0;
        if (tet_in_domain && !tet_in_domain[t])
            continue;
        for (i = 0; i < 4; i++)
            above += (int)(c[i] = cls[q[i]]);
        if (above == 0 || above == 4)
            continue;
        st = svam__lx_level_polygon(&x, (uint32_t)t, c, 0, p, &n);
        if (!st)
            st = svam__lx_emit(&x, 0, p, n, 0, (uint32_t)t, 0);
    }
    if (!st && x.collapsed)
        st = svam__layers_cancel_pairs(ctx, &x.pts, &x.tris[0]);
    if (!st)
        st = svam__layers_assemble(ctx, &x.pts, &x.tris[0], 0, out, NULL, NULL);
    svam__lx_free(&x);
    svam__free(ctx, cls);
    return st;
}
