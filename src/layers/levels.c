/* layers/levels.c — options, interface levels, vertex classification and the exact
 * per-tet volume fraction below a level.
 * Based on: the truncated-power (B-spline) formula for the distribution of a linear
 * function over a simplex, Σ_i (c − f_i)_+³ / Π_{j≠i}(f_j − f_i) (docs/design.md §5),
 * rewritten per case so that every term is a non-negative ratio (no cancellation, ties allowed). */
#include "layers/internal.h"
#include <math.h>
#include <string.h>

#define SVAM__LAYERS_MAX_N (1 << 24)

void svam_layers_options_init(svam_layers_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->struct_size = sizeof *opt;
    opt->layers = 1;
    opt->fill = 0.5;
    opt->u_min = 0.0;
    opt->u_max = 1.0;
}

/* Levels given by the caller: checked, then copied. */
static svam_status copy_levels(svam_ctx *ctx, const svam_layers_options *opt, double **levels,
                               size_t *nlevels)
{
    size_t i, n = opt->nlevels;
    double *lev;
    for (i = 0; i < n; i++)
        if (!isfinite(opt->levels[i]) || !(opt->levels[i] > opt->u_min) ||
            !(opt->levels[i] < opt->u_max) || (i > 0 && !(opt->levels[i] > opt->levels[i - 1])))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: level %zu (%g) is not finite, "
                              "ascending and inside (%g, %g)", i, opt->levels[i], opt->u_min,
                              opt->u_max);
    lev = (double *)svam__malloc_array(ctx, n ? n : 1, sizeof *lev);
    if (!lev)
        return svam__nomem(ctx, "layer levels");
    if (n)
        memcpy(lev, opt->levels, n * sizeof *lev);
    *levels = lev;
    *nlevels = n;
    return SVAM_OK;
}

svam_status svam__layers_levels(svam_ctx *ctx, const svam_layers_options *opt,
                                double **levels, size_t *nlevels)
{
    int n = opt->layers, p;
    double f = opt->fill, span = opt->u_max - opt->u_min;
    double *lev;
    size_t cnt = 0, i;
    *levels = NULL;
    *nlevels = 0;
    if (n < 1 || n > SVAM__LAYERS_MAX_N)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: N = %d layers, must be 1..%d", n,
                          SVAM__LAYERS_MAX_N);
    if (!(f > 0.0 && f < 1.0))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: fill factor %g not in (0, 1)", f);
    if (!isfinite(opt->u_min) || !isfinite(opt->u_max) || !(span > 0.0) || !isfinite(span))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: field range [%g, %g] is not a finite "
                          "increasing interval", opt->u_min, opt->u_max);
    if (opt->levels)
        return copy_levels(ctx, opt, levels, nlevels);
    lev = (double *)svam__malloc_array(ctx, 2 * (size_t)n + 1, sizeof *lev);
    if (!lev)
        return svam__nomem(ctx, "layer levels");
    for (p = 0; 2.0 * p < n; p++) {
        double s0 = 2.0 * p / n, s1 = (2.0 * p + 2.0 * f) / n;
        if (p > 0)
            lev[cnt++] = opt->u_min + s0 * span;
        if (s1 < 1.0)
            lev[cnt++] = opt->u_min + s1 * span;
    }
    for (i = 1; i < cnt; i++)
        if (!(lev[i] > lev[i - 1])) {
            svam__free(ctx, lev);
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: levels %zu and %zu coincide in "
                              "double precision (range [%g, %g] too narrow for %d layers)",
                              i - 1, i, opt->u_min, opt->u_max, n);
        }
    *levels = lev;
    *nlevels = cnt;
    return SVAM_OK;
}

svam_status svam__layers_check_input(svam_ctx *ctx, const svam_tetmesh *m, const double *u)
{
    size_t i;
    if (!m || !u || (m->nt && (!m->T || !m->V)))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: NULL mesh, field or array");
    if (m->nv >= UINT32_MAX)
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: %zu vertices exceed 32-bit ids", m->nv);
    for (i = 0; i < 4 * m->nt; i++)
        if (m->T[i] >= m->nv)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: tet %zu uses vertex %u, only %zu "
                              "vertices", i / 4, m->T[i], m->nv);
    for (i = 0; i < m->nv; i++) {
        if (!isfinite(u[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: field value at vertex %zu is "
                              "not finite", i);
        if (!isfinite(m->V[3 * i]) || !isfinite(m->V[3 * i + 1]) || !isfinite(m->V[3 * i + 2]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layers: vertex %zu has a non-finite "
                              "coordinate", i);
    }
    return SVAM_OK;
}

/* Number of levels <= x (so a value equal to a level counts as above it). */
static uint32_t band_of(const double *lev, size_t nlev, double x)
{
    size_t lo = 0, hi = nlev;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (lev[mid] <= x)
            lo = mid + 1;
        else
            hi = mid;
    }
    return (uint32_t)lo;
}

svam_status svam__layers_classify(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                  const double *lev, size_t nlev, uint32_t **cls)
{
    size_t i;
    uint32_t *c = (uint32_t *)svam__malloc_array(ctx, m->nv, sizeof *c);
    *cls = NULL;
    if (!c)
        return svam__nomem(ctx, "vertex classes");
    for (i = 0; i < m->nv; i++)
        c[i] = band_of(lev, nlev, u[i]);
    *cls = c;
    return SVAM_OK;
}

/* The bounds of band j, [lower, upper), as levels (±HUGE_VAL past the first and last). */
static double band_lower(const double *lev, uint32_t j) { return j > 0 ? lev[j - 1] : -HUGE_VAL; }
static double band_upper(const double *lev, size_t nlev, uint32_t j)
{
    return j < nlev ? lev[j] : HUGE_VAL;
}

/* Move *w towards target, staying in the band [lo, hi) and not past its middle (when
 * both bounds are levels), so that moving one end of the band never crowds the other.
 * 1 if *w changed. */
static int move_in_band(double *w, double target, double lo, double hi)
{
    double mid = 0.5 * (lo + hi);
    if (isfinite(mid)) { /* not past the middle, and never back past *w */
        int up = target > *w;
        double cap = up ? (mid > *w ? mid : *w) : (mid < *w ? mid : *w);
        if (up ? target > cap : target < cap)
            target = cap;
    }
    if (!(target >= lo && target < hi) || target == *w)
        return 0;
    *w = target;
    return 1;
}

/* One sweep over the edges of every tet whose ends lie in different bands. Along such an
 * edge of length len and value difference Δ, the crossing of the upper end's lower level
 * lies (w_hi − level)·len/Δ from that end; asking w_hi − level >= gap·Δ/len (and the
 * same at the lower end) keeps both crossings at least gap from the ends, where gap is
 * the clearance, or a quarter of the edge on an edge shorter than four clearances.
 * Raising one end grows Δ for its other edges, hence the sweeps. moved[v] is set for
 * every value changed; returns how many changes the sweep made. */
static size_t clearance_sweep(const svam_tetmesh *m, const double *lev, size_t nlev,
                              const uint32_t *band, double clearance, double *w,
                              uint8_t *moved)
{
    static const uint8_t ends[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    size_t t, changes = 0;
    int e;
    for (t = 0; t < m->nt; t++) {
        const uint32_t *q = m->T + 4 * t;
        for (e = 0; e < 6; e++) {
            uint32_t a = q[ends[e][0]], b = q[ends[e][1]], hi, lo;
            const double *pa = m->V + 3 * (size_t)a, *pb = m->V + 3 * (size_t)b;
            double dx, dy, dz, len, gap, need, below_hi, above_lo;
            if (band[a] == band[b])
                continue;
            hi = band[a] > band[b] ? a : b;
            lo = hi == a ? b : a;
            dx = pa[0] - pb[0], dy = pa[1] - pb[1], dz = pa[2] - pb[2];
            len = sqrt(dx * dx + dy * dy + dz * dz);
            if (!(len > 0))
                continue;
            /* on an edge shorter than 4·clearance, a quarter of its length */
            gap = len > 4.0 * clearance ? clearance : 0.25 * len;
            need = gap * (w[hi] - w[lo]) / len;
            below_hi = band_lower(lev, band[hi]);
            above_lo = band_upper(lev, nlev, band[lo]);
            if (w[hi] - below_hi < need &&
                move_in_band(&w[hi], below_hi + need, below_hi, band_upper(lev, nlev, band[hi])))
                changes += moved[hi] = 1;
            need = gap * (w[hi] - w[lo]) / len; /* Δ may have grown just above */
            if (above_lo - w[lo] < need &&
                move_in_band(&w[lo], above_lo - need, band_lower(lev, band[lo]), above_lo))
                changes += moved[lo] = 1;
        }
    }
    return changes;
}

svam_status svam__layers_clear_levels(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                      const double *lev, size_t nlev, const uint32_t *band,
                                      double clearance, double **u_out, size_t *moved)
{
    double *w = (double *)svam__malloc_array(ctx, m->nv ? m->nv : 1, sizeof *w);
    uint8_t *mv = (uint8_t *)svam__calloc(ctx, m->nv ? m->nv : 1, 1);
    size_t i;
    int sweep;
    *u_out = NULL;
    *moved = 0;
    if (!w || !mv) {
        svam__free(ctx, w);
        svam__free(ctx, mv);
        return svam__nomem(ctx, "cleared field");
    }
    if (m->nv)
        memcpy(w, u, m->nv * sizeof *w);
    /* Each sweep's changes are a factor ~clearance/len smaller than the last one's, so a
       few sweeps reach the fixed point; the cap only bounds pathological meshes. */
    for (sweep = 0; sweep < 16; sweep++)
        if (!clearance_sweep(m, lev, nlev, band, clearance, w, mv))
            break;
    for (i = 0; i < m->nv; i++)
        *moved += mv[i];
    svam__free(ctx, mv);
    *u_out = w;
    return SVAM_OK;
}

static void sort4(double f[4])
{
    int i, j;
    for (i = 1; i < 4; i++) {
        double v = f[i];
        for (j = i; j > 0 && f[j - 1] > v; j--)
            f[j] = f[j - 1];
        f[j] = v;
    }
}

double svam_layers_fraction_below(const double fin[4], double c)
{
    double f[4], a, b, p, q, num, den;
    memcpy(f, fin, sizeof f);
    sort4(f);
    if (c <= f[0])
        return 0.0;
    if (c >= f[3])
        return 1.0;
    if (c <= f[1]) /* one vertex below: a corner tet, product of edge fractions */
        return ((c - f[0]) / (f[1] - f[0])) * ((c - f[0]) / (f[2] - f[0])) *
               ((c - f[0]) / (f[3] - f[0]));
    if (c >= f[2]) /* one vertex above */
        return 1.0 - ((f[3] - c) / (f[3] - f[0])) * ((f[3] - c) / (f[3] - f[1])) *
                     ((f[3] - c) / (f[3] - f[2]));
    /* Two below, two above: the two-term formula with the common factor (f1 − f0)
     * divided out; a, b, p, q > 0 so no term cancels. */
    a = c - f[0];
    b = c - f[1];
    p = f[2] - c;
    q = f[3] - c;
    num = p * q * (a * a + a * b + b * b) + (p + q) * a * b * (a + b) + a * a * b * b;
    den = (p + a) * (q + a) * (p + b) * (q + b);
    return num / den;
}
