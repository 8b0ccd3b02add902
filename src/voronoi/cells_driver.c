/* voronoi/cells_driver.c — svam_voronoi_cells: the bounding box, the samples (with their
 * mirrored feet across narrow gaps and a small deterministic jitter), the Delaunay, the
 * cells (cells.c) and their exact check against the components (cells_check.c), halving
 * the spacing while a cell wall meets a component; and the public cells helpers. */
#include "voronoi/internal.h"
#include "svam/mesh.h"
#include <math.h>
#include <string.h>

#define NONE 0xFFFFFFFFu
/* Automatic spacing: any resampling before SPACING_TRIES may halve h where a wall meets a
 * component; after that a wall meeting a component is the SVAM_E_GEOMETRY naming both.
 * (Narrow gaps are sampled by their mirrored feet, not by a smaller h.) Each resampling
 * rebuilds the Delaunay, so this bounds the cost at about 8 cell builds. */
#define SPACING_TRIES 8

/* The box: see svam_cells_options. */
static void make_box(const svam_mesh *comp, size_t ncomp, const svam_cells_options *o,
                     double *box)
{
    double all[6], ctr[3], half = 0, dmax = 0;
    size_t i, j;
    int a;
    for (a = 0; a < 3; a++) {
        all[a] = HUGE_VAL;
        all[a + 3] = -HUGE_VAL;
    }
    for (i = 0; i < ncomp; i++) {
        double b[6], ci[3];
        svam_mesh_bbox(&comp[i], b);
        for (a = 0; a < 3; a++) {
            if (b[a] < all[a]) all[a] = b[a];
            if (b[a + 3] > all[a + 3]) all[a + 3] = b[a + 3];
            ci[a] = 0.5 * (b[a] + b[a + 3]);
        }
        for (j = 0; j < i; j++) {
            double bj[6], dd = 0;
            svam_mesh_bbox(&comp[j], bj);
            for (a = 0; a < 3; a++) {
                double x = ci[a] - 0.5 * (bj[a] + bj[a + 3]);
                dd += x * x;
            }
            if (sqrt(dd) > dmax)
                dmax = sqrt(dd);
        }
        if (ncomp == 1) {
            double dd = 0;
            for (a = 0; a < 3; a++)
                dd += (b[a + 3] - b[a]) * (b[a + 3] - b[a]);
            dmax = sqrt(dd);
        }
    }
    if (!(dmax > 0)) {
        double dd = 0;
        for (a = 0; a < 3; a++)
            dd += (all[a + 3] - all[a]) * (all[a + 3] - all[a]);
        dmax = dd > 0 ? sqrt(dd) : 1.0;
    }
    for (a = 0; a < 3; a++)
        ctr[a] = 0.5 * (all[a] + all[a + 3]);
    half = 0.5 * o->box_scale * dmax;
    for (a = 0; a < 3; a++) {
        double need = (all[a + 3] - all[a]) * 0.5 + 0.1 * dmax;
        if (need > half) half = need;
        if (o->has_extra_bbox) {
            double e1 = ctr[a] - o->extra_bbox[a] + 0.1 * dmax, e2 = o->extra_bbox[a + 3] - ctr[a] + 0.1 * dmax;
            if (e1 > half) half = e1;
            if (e2 > half) half = e2;
        }
    }
    /* an irrational-looking factor keeps the planes off lattice-aligned Voronoi vertices */
    half *= 1.0000000372529;
    for (a = 0; a < 3; a++) {
        box[a] = ctr[a] - half;
        box[a + 3] = ctr[a] + half;
    }
}

/* Move every sample by a deterministic pseudo-random offset of at most amp per axis.
 * Samples of meshes with symmetries (boxes facing each other, lattice coordinates) are
 * exactly co-circular across labels; the union of one label's Voronoi cells is then
 * genuinely non-manifold (two cells of a component touching along a Voronoi edge whose
 * dual facet has zero area). Generic sites have none of that: every Voronoi edge has
 * three cells and every vertex four, so each union is a 2-manifold. The offset (1e-3 h)
 * is far above the rounding of circumcentres and far below anything the cells' shape
 * depends on; the exact checks run on the true components. */
static void jitter(double *p, size_t n, double amp, const double *gap)
{
    size_t i;
    for (i = 0; i < 3 * n; i++) {
        uint64_t x = (uint64_t)i * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
        double a = amp;
        x ^= x >> 31;
        x *= 0xBF58476D1CE4E5B9ull;
        x ^= x >> 29;
        /* across a gap narrower than h the mirrored samples' margin is about
         * gap^2 / h: the offset shrinks with the gap */
        if (gap && 1e-3 * gap[i / 3] < a)
            a = 1e-3 * gap[i / 3];
        p[i] += a * ((double)(x >> 11) / 4503599627370496.0 - 1.0);
    }
}

/* One sampling + Delaunay + cells attempt at spacing h. */
static svam_status attempt(svam_ctx *ctx, const svam_mesh *comp, size_t ncomp,
                           const svam__comp_tris *sc, const svam_cells_options *o, double h,
                           svam_cells *out, double *pairmin)
{
    svam__vec pts, lab, gap;
    svam__sample_scene ss;
    svam_delaunay d;
    svam_status st = SVAM_OK;
    int32_t *vlab = NULL;
    size_t i, maxs = o->max_sites ? o->max_sites : SVAM_CELLS_DEFAULT_MAX_SITES;
    double est = 8, L = out->box[3] - out->box[0];
    memset(&d, 0, sizeof d);
    svam__vec_init(&pts, 3 * sizeof(double));
    svam__vec_init(&lab, sizeof(int32_t));
    svam__vec_init(&gap, sizeof(double));
    for (i = 0; i < ncomp; i++)
        est += svam__sample_count(&comp[i], h);
    if (est > (double)maxs)
        return svam__fail(ctx, SVAM_E_LIMIT,
                          "cells: spacing %g would need about %.0f sites (limit %zu)", h, est, maxs);
    for (i = 0; i < ncomp && !st; i++)
        st = svam__sample_mesh(ctx, &comp[i], h, (int32_t)i, &pts, &lab);
    ss.comp = comp, ss.bvh = &sc->bvh, ss.tri_comp = sc->tri_comp, ss.tri_local = sc->tri_local;
    if (!st && ncomp > 1) /* mirrored samples across the narrow gaps (sample.c) */
        st = svam__sample_feet(ctx, &ss, 2.0 * h, &pts, &lab, &gap);
    if (!st)
        jitter((double *)pts.data, pts.len, 1e-3 * h, gap.len ? (const double *)gap.data : NULL);
    for (i = 0; i < 8 && !st; i++) {
        double p[3];
        int a;
        for (a = 0; a < 3; a++)
            p[a] = 0.5 * (out->box[a] + out->box[a + 3]) + ((i >> a) & 1 ? 3.0 : -3.0) * L;
        st = svam__vec_push(ctx, &pts, p, 1);
        if (!st) {
            int32_t m1 = -1;
            st = svam__vec_push(ctx, &lab, &m1, 1);
        }
    }
    if (st)
        goto done;
    if ((st = svam_delaunay3d(ctx, (const double *)pts.data, pts.len, NULL, &d)) != SVAM_OK)
        goto done;
    vlab = svam__malloc_array(ctx, d.nv, sizeof *vlab);
    if (!vlab) {
        st = svam__nomem(ctx, "site labels");
        goto done;
    }
    for (i = 0; i < d.nv; i++)
        vlab[i] = -2;
    for (i = 0; i < pts.len; i++) {
        int32_t l = SVAM__VEC_AT(&lab, int32_t, i);
        uint32_t v = d.vmap[i];
        if (vlab[v] != -2 && vlab[v] != l) { /* samples of two components at one point */
            st = vlab[v] < 0 || l < 0 /* the far sentinels lie 3 box sides out */
                     ? svam__fail(ctx, SVAM_E_INTERNAL, "cells: a sample on a box sentinel")
                     : svam__cells_touch_fail(ctx, o->names, (size_t)vlab[v], (size_t)l,
                                              d.V + 3 * (size_t)v, " (a common sample point)");
            goto done;
        }
        vlab[v] = l;
    }
    if ((st = svam__cells_from_delaunay(ctx, &d, vlab, ncomp, pairmin, out)) != SVAM_OK)
        goto done;
    out->ntets = d.nt;
    out->nsites = d.nv;
    out->sites = svam__malloc_array(ctx, d.nv, 3 * sizeof *out->sites);
    out->site_label = svam__malloc_array(ctx, d.nv, sizeof *out->site_label);
    if (!out->sites || !out->site_label) {
        st = svam__nomem(ctx, "cells output");
        goto done;
    }
    memcpy(out->sites, d.V, d.nv * 3 * sizeof *d.V);
    memcpy(out->site_label, vlab, d.nv * sizeof *vlab);
done:
    svam__free(ctx, vlab);
    svam_delaunay_free(ctx, &d);
    svam__vec_free(ctx, &pts);
    svam__vec_free(ctx, &lab);
    svam__vec_free(ctx, &gap);
    return st;
}

static void clear_cells(svam_ctx *ctx, svam_cells *out)
{
    double box[6];
    size_t n = out->ncomp;
    memcpy(box, out->box, sizeof box);
    svam_cells_free(ctx, out);
    memcpy(out->box, box, sizeof box);
    out->ncomp = n;
}

svam_status svam_voronoi_cells(svam_ctx *ctx, const svam_mesh *components, size_t ncomp,
                               const svam_cells_options *opt, svam_cells *out)
{
    svam_cells_options o;
    svam__comp_tris sc;
    svam_status st;
    double h, maxdiag = 0;
    size_t i;
    int tries;
    double *pairmin = NULL;
    if (!ctx || !out)
        return SVAM_E_INVALID_ARG;
    memset(out, 0, sizeof *out);
    if (!components || ncomp == 0)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "cells: no components");
    svam_cells_options_init(&o);
    if (svam__options_check(ctx, opt, sizeof *opt, "svam_cells_options"))
        return SVAM_E_INVALID_ARG;
    if (opt)
        o = *opt;
    if (!(o.box_scale >= 1.0) || !(o.spacing >= 0) || !isfinite(o.spacing) || !isfinite(o.box_scale))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "cells: box_scale must be >= 1 and spacing >= 0 (got %g, %g)",
                          o.box_scale, o.spacing);
    for (i = 0; i < ncomp; i++) {
        double b[6], dd = 0;
        int a;
        if ((st = svam__mesh_validate(ctx, &components[i])) != SVAM_OK)
            return svam__prefix(ctx, st, "component %zu", i + 1);
        if (components[i].nt == 0)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "component %zu has no triangles", i + 1);
        svam_mesh_bbox(&components[i], b);
        for (a = 0; a < 3; a++)
            dd += (b[a + 3] - b[a]) * (b[a + 3] - b[a]);
        if (sqrt(dd) > maxdiag)
            maxdiag = sqrt(dd);
    }
    if (!(maxdiag > 0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "cells: the components have no extent");
    if (ncomp > 4096)
        return svam__fail(ctx, SVAM_E_LIMIT, "cells: %zu components (at most 4096)", ncomp);
    pairmin = svam__malloc_array(ctx, ncomp * ncomp, sizeof *pairmin);
    if (!pairmin)
        return svam__nomem(ctx, "cells");
    if ((st = svam__comp_tris_build(ctx, components, ncomp, &sc)) != SVAM_OK) {
        svam__free(ctx, pairmin);
        return st;
    }
    if ((st = svam__cells_check_overlap(ctx, components, &sc, o.names)) != SVAM_OK)
        goto done;
    make_box(components, ncomp, &o, out->box);
    out->ncomp = ncomp;
    h = o.spacing > 0 ? o.spacing : maxdiag / 20.0;
    for (tries = 0;; tries++) {
        int ca = -1, cb = -1;
        st = attempt(ctx, components, ncomp, &sc, &o, h, out, pairmin);
        if (st)
            goto done;
        out->spacing = h;
        if (o.skip_checks)
            break;
        st = svam__cells_check_facets(ctx, components, &sc, out, &ca, &cb);
        if (st == SVAM_E_GEOMETRY) {
            if (o.spacing == 0 && tries < SPACING_TRIES) {
                h *= 0.5;
                clear_cells(ctx, out);
                continue;
            }
            st = svam__fail(ctx, SVAM_E_GEOMETRY,
                            "components %d and %d are too close for spacing %g: a cell facet "
                            "between them meets component %d (closest samples %g apart)",
                            (ca < cb ? ca : cb) + 1, (ca < cb ? cb : ca) + 1, h, ca + 1,
                            ca >= 0 && cb >= 0
                                ? pairmin[(size_t)ca * ncomp + (size_t)cb] <
                                          pairmin[(size_t)cb * ncomp + (size_t)ca]
                                      ? pairmin[(size_t)ca * ncomp + (size_t)cb]
                                      : pairmin[(size_t)cb * ncomp + (size_t)ca]
                                : 0.0);
        }
        break;
    }
done:
    svam__comp_tris_free(ctx, &sc);
    svam__free(ctx, pairmin);
    if (st)
        svam_cells_free(ctx, out);
    return st;
}

/* ---- public ------------------------------------------------------------------------ */

void svam_cells_options_init(svam_cells_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
    opt->box_scale = 5.0;
}

void svam_cells_free(svam_ctx *ctx, svam_cells *c)
{
    if (!c)
        return;
    svam__free(ctx, c->V);
    svam__free(ctx, c->T);
    svam__free(ctx, c->label);
    svam__free(ctx, c->cell_first);
    svam__free(ctx, c->cell_tris);
    svam__free(ctx, c->cell_flip);
    svam__free(ctx, c->cell_volume);
    svam__free(ctx, c->sites);
    svam__free(ctx, c->site_label);
    memset(c, 0, sizeof *c);
}

svam_status svam_cells_extract(svam_ctx *ctx, const svam_cells *cells, size_t c, svam_mesh *out)
{
    size_t a, b, i, nv = 0;
    uint32_t *map;
    memset(out, 0, sizeof *out);
    if (!cells || c >= cells->ncomp)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "cells: no cell %zu", c);
    a = cells->cell_first[c];
    b = cells->cell_first[c + 1];
    map = svam__malloc_array(ctx, cells->nv ? cells->nv : 1, sizeof *map);
    out->T = svam__malloc_array(ctx, b - a, 3 * sizeof *out->T);
    out->V = svam__malloc_array(ctx, 3 * (b - a), 3 * sizeof *out->V);
    if (!map || !out->T || !out->V) {
        svam__free(ctx, map);
        svam_mesh_free(ctx, out);
        return svam__nomem(ctx, "cell mesh");
    }
    for (i = 0; i < cells->nv; i++)
        map[i] = NONE;
    for (i = a; i < b; i++) {
        const uint32_t *t = cells->T + 3 * (size_t)cells->cell_tris[i];
        int k;
        for (k = 0; k < 3; k++) {
            int kk = cells->cell_flip[i] ? (k == 1 ? 2 : k == 2 ? 1 : 0) : k;
            uint32_t v = t[kk];
            if (map[v] == NONE) {
                map[v] = (uint32_t)nv;
                memcpy(out->V + 3 * nv, cells->V + 3 * (size_t)v, 3 * sizeof(double));
                nv++;
            }
            out->T[3 * (i - a) + (size_t)k] = map[v];
        }
    }
    out->nv = nv;
    out->nt = b - a;
    svam__free(ctx, map);
    return SVAM_OK;
}
