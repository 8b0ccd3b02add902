/* svam/layer_levels.c — pipeline stage 5a: which tets lie inside the outline (and how
 * much of each), the field whose levels become the interfaces (equal layers by default)
 * and the interface levels (fill factor by volume by default).
 * Based on: interval volumes of a P1 field (the exact per-tet volume below a level),
 * the coarea formula for equal layers (layers/equalize.c). */
#define _XOPEN_SOURCE 700
#include "svam/internal.h"
#include <math.h>
#include <string.h>

/* Above this many triangle visits (tets × outline triangles) the fill measure decides
 * "inside the outline" by the outline's bounding box instead of the winding number: the
 * exact test would take longer than the rest of the run. It changes only which pieces
 * count towards the fill-by-volume levels and the report's volumes near the outline. */
#define WINDING_VISITS_MAX 4e8

/* Which tets lie inside the outline, and the pieces of them that do. A tet whose four
 * vertices are inside is inside whole; one with some vertices in and some out is split
 * twice by midpoints (64 equal sub-tets, u interpolated) and each sub-tet whose centroid
 * is inside counts. The generalised winding number decides inside; beyond about 4e8
 * triangle visits only the outline's bounding box does. */
typedef struct fill_piece {
    double f[4]; /* u at the corners */
    double vol;
} fill_piece;

typedef struct inside_test {
    const svam_mesh *outline;
    double box[6];
    int use_winding;
} inside_test;

static int point_inside(const inside_test *it, const double c[3])
{
    if (!it->outline)
        return 1;
    if (c[0] < it->box[0] || c[1] < it->box[1] || c[2] < it->box[2] || c[0] > it->box[3] ||
        c[1] > it->box[4] || c[2] > it->box[5])
        return 0;
    return !it->use_winding || svam_mesh_winding_number(it->outline, c) >= 0.5;
}

/* Split (P, f) by midpoints depth times; push the sub-tets whose centroid is inside. */
static svam_status push_inside_parts(svam_ctx *ctx, const inside_test *it, const double P[4][3],
                                     const double f[4], double vol, int depth, svam__vec *out)
{
    static const int kids[8][4] = {{0, 4, 5, 6}, {4, 1, 7, 8}, {5, 7, 2, 9}, {6, 8, 9, 3},
                                   {5, 8, 4, 7}, {5, 8, 7, 9}, {5, 8, 9, 6}, {5, 8, 6, 4}};
    static const int mid[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    double Q[10][3], g[10];
    int i, k;
    if (depth == 0) {
        double c[3];
        fill_piece pc;
        for (k = 0; k < 3; k++)
            c[k] = 0.25 * (P[0][k] + P[1][k] + P[2][k] + P[3][k]);
        if (!point_inside(it, c))
            return SVAM_OK;
        memcpy(pc.f, f, sizeof pc.f);
        pc.vol = vol;
        return svam__vec_push(ctx, out, &pc, 1);
    }
    for (i = 0; i < 4; i++) {
        memcpy(Q[i], P[i], sizeof Q[i]);
        g[i] = f[i];
    }
    for (i = 0; i < 6; i++) { /* m01 m02 m03 m12 m13 m23 = 4..9 */
        for (k = 0; k < 3; k++)
            Q[4 + i][k] = 0.5 * (P[mid[i][0]][k] + P[mid[i][1]][k]);
        g[4 + i] = 0.5 * (f[mid[i][0]] + f[mid[i][1]]);
    }
    for (i = 0; i < 8; i++) {
        double CP[4][3], cf[4];
        svam_status st;
        for (k = 0; k < 4; k++) {
            memcpy(CP[k], Q[kids[i][k]], sizeof CP[k]);
            cf[k] = g[kids[i][k]];
        }
        st = push_inside_parts(ctx, it, (const double(*)[3])CP, cf, vol / 8.0, depth - 1, out);
        if (st)
            return st;
    }
    return SVAM_OK;
}

/* *mask_out: #nt bytes, 1 where the tet's four vertices are inside; *weight_out: #nt doubles,
 * the volume of each tet's pieces inside (what the layer statistics weigh). */
static svam_status tets_inside_outline(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                                       const svam_mesh *outline, const uint8_t *domain,
                                       uint8_t **mask_out, double **weight_out,
                                       svam__vec *pieces)
{
    inside_test it;
    uint8_t *vin = (uint8_t *)svam__calloc(ctx, tm->nv, 1);
    uint8_t *mask = (uint8_t *)svam__calloc(ctx, tm->nt, 1);
    double *weight = (double *)svam__calloc(ctx, tm->nt ? tm->nt : 1, sizeof(double));
    svam_status st = SVAM_OK;
    size_t t, v;
    int k;
    it.outline = outline;
    it.use_winding = outline && (double)tm->nt * (double)outline->nt <= WINDING_VISITS_MAX;
    if (outline)
        svam_mesh_bbox(outline, it.box);
    if (!vin || !mask || !weight) {
        svam__free(ctx, vin), svam__free(ctx, mask), svam__free(ctx, weight);
        return svam__nomem(ctx, "tets inside the outline");
    }
    /* 2 = not classified yet, then 0/1 */
    memset(vin, 2, tm->nv);
    for (t = 0; t < tm->nt && !st; t++) {
        double P[4][3], f[4], c[3] = {0, 0, 0};
        size_t first = pieces->len, i;
        int nin = 0;
        if (domain && !domain[t])
            continue;
        for (k = 0; k < 4; k++) {
            v = tm->T[4 * t + k];
            if (vin[v] == 2)
                vin[v] = (uint8_t)point_inside(&it, tm->V + 3 * v);
            nin += vin[v];
            memcpy(P[k], tm->V + 3 * v, sizeof P[k]);
            f[k] = u[v];
            c[0] += 0.25 * P[k][0], c[1] += 0.25 * P[k][1], c[2] += 0.25 * P[k][2];
        }
        if (nin == 0)
            continue;
        mask[t] = nin == 4;
        st = push_inside_parts(ctx, &it, (const double(*)[3])P, f, svam__tet_volume(tm, t),
                               nin == 4 ? 0 : 2, pieces);
        for (i = first; i < pieces->len; i++)
            weight[t] += ((const fill_piece *)pieces->data)[i].vol;
    }
    svam__free(ctx, vin);
    if (st) {
        svam__free(ctx, mask), svam__free(ctx, weight);
        return st;
    }
    *mask_out = mask;
    *weight_out = weight;
    return SVAM_OK;
}

/* Interface levels that give each period of two bands (2p/N <= u < (2p+2)/N) the fill
 * factor f BY VOLUME inside the outline: the period boundaries stay at 2p/N, the level
 * between the two materials of period p is moved to where the material-1 part holds
 * the fraction f of the period's volume (bisection on the exact per-tet volume
 * formula). The field rule (2p+2f)/N of docs/design.md §2 gives the same levels where |grad u|
 * is constant across a period; where it is not (the layers thicken away from a
 * component) it leaves material 1 short of f. */
typedef struct period_piece {
    double f[4];
    double vol;
    double below_s0; /* its volume fraction below the period's start */
} period_piece;

/* The pieces whose range of u meets (s0, s1), with their fraction below s0: the only
 * ones whose volume between s0 and a level c in the period depends on c. */
static size_t period_pieces(const svam__vec *pieces, double s0, double s1, period_piece *out)
{
    const fill_piece *pc = (const fill_piece *)pieces->data;
    size_t i, n = 0;
    for (i = 0; i < pieces->len; i++) {
        const double *f = pc[i].f;
        double mn = f[0], mx = f[0];
        int k;
        for (k = 1; k < 4; k++)
            mn = f[k] < mn ? f[k] : mn, mx = f[k] > mx ? f[k] : mx;
        if (mx <= s0 || mn >= s1)
            continue;
        memcpy(out[n].f, f, sizeof out[n].f);
        out[n].vol = pc[i].vol;
        out[n].below_s0 = svam_layers_fraction_below(f, s0);
        n++;
    }
    return n;
}

/* The volume of the pieces between s0 and c. */
static double volume_from_start(const period_piece *pp, size_t n, double c)
{
    double sum = 0;
    size_t i;
    for (i = 0; i < n; i++)
        sum += pp[i].vol * (svam_layers_fraction_below(pp[i].f, c) - pp[i].below_s0);
    return sum;
}

/* The fill level of a period is found by regula falsi on the volume between s0 and c
 * (continuous, nondecreasing, a piecewise cubic in c), with the Illinois rule (the side
 * that stays halves its weight, so neither end sticks) and a bisection whenever a step
 * would leave the bracket. It stops when the volume is within FILL_VOLUME_TOL of the
 * period's, far below the volume balance the report checks (1e-6), or after
 * FILL_STEPS_MAX steps (bisection alone would reach 2^-60 of the period by then). */
#define FILL_VOLUME_TOL 1e-12
#define FILL_STEPS_MAX 60

/* The level c in (s0, s1) where the pieces' volume from s0 is target (0 < target < total
 * = that volume at s1). */
static double fill_level(const period_piece *pp, size_t n, double s0, double s1,
                         double target, double total)
{
    double a = s0, b = s1, fa = -target, fb = total - target, c = 0.5 * (s0 + s1);
    int it, side = 0;
    for (it = 0; it < FILL_STEPS_MAX; it++) {
        double fc;
        c = fb != fa ? b - fb * (b - a) / (fb - fa) : 0.5 * (a + b);
        if (!(c > a && c < b))
            c = 0.5 * (a + b);
        fc = volume_from_start(pp, n, c) - target;
        if (fabs(fc) <= FILL_VOLUME_TOL * total || !(b - a > 0))
            break;
        if (fc < 0) {
            a = c, fa = fc;
            if (side == -1)
                fb *= 0.5;
            side = -1;
        } else {
            b = c, fb = fc;
            if (side == 1)
                fa *= 0.5;
            side = 1;
        }
    }
    return c;
}

static svam_status balanced_levels(svam_ctx *ctx, const svam__vec *pieces, int n, double fill,
                                   double **out, size_t *nout)
{
    double *lev = (double *)svam__malloc_array(ctx, 2 * (size_t)n + 1, sizeof(double));
    period_piece *pp = (period_piece *)svam__malloc_array(ctx, pieces->len ? pieces->len : 1,
                                                          sizeof(period_piece));
    size_t cnt = 0;
    int p;
    svam_status st = SVAM_OK;
    if (!lev || !pp) {
        svam__free(ctx, lev), svam__free(ctx, pp);
        return svam__nomem(ctx, "fill levels");
    }
    for (p = 0; 2 * p < n && !st; p++) {
        double s0 = 2.0 * p / n, s1 = (2.0 * p + 2.0) / n, field = (2.0 * p + 2.0 * fill) / n;
        double total;
        size_t npp;
        if (p > 0)
            lev[cnt++] = s0;
        if (field >= 1.0)
            continue;
        npp = period_pieces(pieces, s0, s1, pp);
        total = s1 > 1.0 ? 0 : volume_from_start(pp, npp, s1);
        if (!(total > 0)) { /* odd N's last half period, or no volume: the field rule */
            lev[cnt++] = field;
            continue;
        }
        lev[cnt++] = fill_level(pp, npp, s0, s1, fill * total, total);
        st = svam__progress(ctx, "layers", (2.0 * p + 2.0) / n);
    }
    svam__free(ctx, pp);
    if (st) {
        svam__free(ctx, lev);
        return st;
    }
    *out = lev;
    *nout = cnt;
    return SVAM_OK;
}

void svam__levels_free(svam_ctx *ctx, svam__levels *lv)
{
    svam__free(ctx, lv->whole);
    svam__free(ctx, lv->inside_volume);
    svam__free(ctx, lv->own_field);
    svam__free(ctx, lv->levels);
    memset(lv, 0, sizeof *lv);
}

/* The field rule of the levels, 2p/N and (2p + 2f)/N inside (0, 1). */
static svam_status field_levels(svam_ctx *ctx, int n, double fill, double **out, size_t *nout)
{
    double *lev = (double *)svam__malloc_array(ctx, 2 * (size_t)n + 1, sizeof(double));
    size_t cnt = 0;
    int p;
    if (!lev)
        return svam__nomem(ctx, "layer levels");
    for (p = 0; 2 * p < n; p++) {
        if (p > 0)
            lev[cnt++] = 2.0 * p / n;
        if ((2.0 * p + 2.0 * fill) / n < 1.0)
            lev[cnt++] = (2.0 * p + 2.0 * fill) / n;
    }
    *out = lev;
    *nout = cnt;
    return SVAM_OK;
}

/* Field and levels for N = n layers: the field u itself (SVAM_LEVELS_FIELD) or u
 * remapped per cell for equal layers (svam_layers_equalize). */
static svam_status levels_for(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                              const int32_t *tet_cell, const svam_mesh *outline,
                              const uint8_t *domain, const svam_options *o, int n,
                              svam__levels *lv)
{
    svam__vec pieces;
    svam_status st;
    memset(lv, 0, sizeof *lv);
    lv->field = u;
    lv->layers = n;
    svam__vec_init(&pieces, sizeof(fill_piece));
    st = tets_inside_outline(ctx, tm, u, outline, domain, &lv->whole, &lv->inside_volume,
                             &pieces);
    if (!st && o->level_rule == SVAM_LEVELS_EQUAL && n > 1) {
        uint8_t *mask = NULL;
        double *weight = NULL;
        lv->own_field = (double *)svam__malloc_array(ctx, tm->nv ? tm->nv : 1, sizeof(double));
        if (!lv->own_field)
            st = svam__nomem(ctx, "equal layers");
        if (!st)
            st = svam_layers_equalize(ctx, tm, u, tet_cell, lv->inside_volume, n,
                                      lv->own_field, &lv->cells_equalized);
        if (!st) { /* the fill pieces again, in the remapped field */
            lv->field = lv->own_field;
            pieces.len = 0;
            st = tets_inside_outline(ctx, tm, lv->field, outline, domain, &mask, &weight,
                                     &pieces);
            svam__free(ctx, mask);
            svam__free(ctx, weight);
        }
    }
    if (!st)
        st = o->fill_by_volume ? balanced_levels(ctx, &pieces, n, o->fill, &lv->levels,
                                                 &lv->nlevels)
                               : field_levels(ctx, n, o->fill, &lv->levels, &lv->nlevels);
    svam__vec_free(ctx, &pieces);
    if (st)
        svam__levels_free(ctx, lv);
    return st;
}

/* The thickest (p95) and thinnest (p1) layers the levels give, inside the outline. */
static svam_status measure(svam_ctx *ctx, const svam_tetmesh *tm, const svam_mesh *outline,
                           const svam__levels *lv, double *p95, double *p1)
{
    svam_layers_thickness th[2];
    svam_status st = svam_layers_measure_thickness(ctx, tm, lv->field, lv->levels, lv->nlevels,
                                                   lv->inside_volume, lv->whole, outline, tm->N,
                                                   svam__outline_diagonal(tm, outline), th,
                                                   NULL);
    *p95 = th[0].p95 > th[1].p95 ? th[0].p95 : th[1].p95;
    *p1 = !th[1].samples || (th[0].samples && th[0].p1 < th[1].p1) ? th[0].p1 : th[1].p1;
    return st;
}

svam_status svam__layer_levels(svam_ctx *ctx, const svam_tetmesh *tm, const double *u,
                               const int32_t *tet_cell, const svam_mesh *outline,
                               const uint8_t *domain, const svam_options *o, svam__levels *lv)
{
    double quarter, target, p95 = 0, p1 = 0, held_p95 = 0, held_p1 = 0;
    int n = 8, round, tried_max = 0, last_n = 8;
    svam__levels held;
    svam_status st;
    if (o->layers > 0)
        return levels_for(ctx, tm, u, tet_cell, outline, domain, o, o->layers, lv);
    /* N from the design frequency: the layers thin about as 1/N, so rounds of
       N <- N·p95/target (rounded up, 5% to spare when too thick) move towards the fewest
       layers with p95 <= target; the fewest that held is kept */
    quarter = svam__quarter_wave_mm(o->design_frequency, o);
    target = 0.9 * quarter; /* the field's p95 reads up to ~15% below the meshes' chords */
    memset(&held, 0, sizeof held);
    for (round = 0; round < 8; round++) {
        int next;
        last_n = n;
        if ((st = levels_for(ctx, tm, u, tet_cell, outline, domain, o, n, lv)) ||
            (st = measure(ctx, tm, outline, lv, &p95, &p1))) {
            svam__levels_free(ctx, &held);
            return st;
        }
        if (p95 <= target) { /* holds: keep it, try fewer */
            svam__levels_free(ctx, &held);
            held = *lv, held_p95 = p95, held_p1 = p1;
            memset(lv, 0, sizeof *lv);
            next = (int)ceil(n * (p95 / target));
            if (next >= n || n == 1)
                break;
        } else {
            svam__levels_free(ctx, lv);
            if (held.levels || tried_max)
                break; /* n + 1 or more held already, or 1000 does not */
            next = (int)ceil(n * (p95 / target) * 1.05);
            if (next >= 1000)
                next = 1000, tried_max = 1;
        }
        n = next < 1 ? 1 : next;
    }
    if (held.levels) {
        *lv = held;
        p95 = held_p95, p1 = held_p1, last_n = lv->layers;
    }
    if (p95 > target)
        st = svam__fail(ctx, SVAM_E_GEOMETRY, "%.4g GHz needs layers <= %.3g mm; %d layers "
                        "still make the thickest (p95) %.3g mm; use a lower frequency",
                        o->design_frequency * 1e-9, quarter, last_n, p95);
    else if (p1 < o->min_wall)
        st = svam__fail(ctx, SVAM_E_GEOMETRY, "%.4g GHz needs layers <= %.3g mm (%d "
                        "layers); the field would make the thinnest (p1) %.3g mm < %.3g mm "
                        "min wall; use fewer layers, a lower frequency or a smaller "
                        "--min-wall", o->design_frequency * 1e-9, quarter, last_n, p1,
                        o->min_wall);
    if (st)
        svam__levels_free(ctx, lv);
    return st;
}
