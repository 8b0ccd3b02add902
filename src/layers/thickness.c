/* layers/thickness.c — how thick the layers are: the distance between consecutive
 * interfaces along the field lines of u, traced through the mesh, as a distribution by
 * volume per material.
 * Based on: streamline tracing in piecewise-linear fields (the exit-face walk of
 * tetrahedral particle tracing, Kipfer et al. 2003 style), weighted percentiles. */
#include "layers/internal.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A path that needs more steps than this (it circles an edge, or ping-pongs between two
 * tets where the discrete gradients of neighbours point against each other) is not a
 * measurement: its sample is dropped and counted. */
#define MAX_STEPS 4096

/* Below this shape quality (6√2·volume / longest edge³, 1 for a regular tet) a tet is
 * flat: its gradient is noise, and it starts no sample. */
#define FLAT_QUALITY 1e-3

/* Chord directions: ∇u, then rings of 8 every 20° up to 20·(RINGS − 1)°. */
#define RINGS 5

/* About this many tets are traced at most. Each line walks tens of tets through up to 33
 * directions, so tracing every tet of a mesh adapted to 0.1 mm (a million tets) took a
 * minute; a sample of this size puts a percentile within about 1% of the volume's rank
 * (binomial standard error sqrt(q(1-q)/n) <= 0.004 at n = 16384). */
#define SAMPLE_TETS 16384

/* A uniform number in [0, 1) from a tet index (splitmix64's finalizer): the choice of the
 * sampled tets is the same on every run and every machine. */
static double unit_hash(size_t t)
{
    uint64_t z = (uint64_t)t + UINT64_C(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    z ^= z >> 31;
    return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

typedef struct frame {
    double p0[3];
    double G[4][3]; /* gradients of the barycentric coordinates */
    double g[3];    /* gradient of u */
    double gn;      /* |g| */
} frame;

/* The barycentric gradients of tet t and the gradient of u in it; 0 if it is flat
 * (zero or non-finite determinant). */
static int tet_frame_q(const svam_tetmesh *m, const double *u, size_t t, frame *f,
                       double *quality)
{
    const uint32_t *q = m->T + 4 * t;
    const double *p[4];
    double e[3][3], c[3][3], det, lmax = 0;
    int i, j, k;
    for (i = 0; i < 4; i++)
        p[i] = m->V + 3 * (size_t)q[i];
    for (i = 0; i < 3; i++)
        for (k = 0; k < 3; k++)
            e[i][k] = p[i + 1][k] - p[0][k];
    for (i = 0; i < 4; i++)
        for (j = i + 1; j < 4; j++) {
            double dx = p[i][0] - p[j][0], dy = p[i][1] - p[j][1], dz = p[i][2] - p[j][2];
            double l = dx * dx + dy * dy + dz * dz;
            lmax = l > lmax ? l : lmax;
        }
    /* rows of the inverse of [e0 e1 e2]ᵀ: c[i] = (e_j × e_k) / det */
    for (i = 0; i < 3; i++) {
        const double *a = e[(i + 1) % 3], *b = e[(i + 2) % 3];
        c[i][0] = a[1] * b[2] - a[2] * b[1];
        c[i][1] = a[2] * b[0] - a[0] * b[2];
        c[i][2] = a[0] * b[1] - a[1] * b[0];
    }
    det = e[0][0] * c[0][0] + e[0][1] * c[0][1] + e[0][2] * c[0][2];
    lmax = sqrt(lmax);
    *quality = lmax > 0 ? 6.0 * sqrt(2.0) * fabs(det) / 6.0 / (lmax * lmax * lmax) : 0;
    if (!(fabs(det) > 0) || !isfinite(det))
        return 0;
    memcpy(f->p0, p[0], sizeof f->p0);
    for (k = 0; k < 3; k++) {
        f->G[1][k] = c[0][k] / det;
        f->G[2][k] = c[1][k] / det;
        f->G[3][k] = c[2][k] / det;
        f->G[0][k] = -(f->G[1][k] + f->G[2][k] + f->G[3][k]);
    }
    for (k = 0; k < 3; k++)
        f->g[k] = u[q[0]] * f->G[0][k] + u[q[1]] * f->G[1][k] + u[q[2]] * f->G[2][k] +
                  u[q[3]] * f->G[3][k];
    f->gn = sqrt(f->g[0] * f->g[0] + f->g[1] * f->g[1] + f->g[2] * f->g[2]);
    return isfinite(f->gn);
}

static int tet_frame(const svam_tetmesh *m, const double *u, size_t t, frame *f)
{
    double quality;
    return tet_frame_q(m, u, t, f, &quality);
}

double svam__layers_gradient_norm(const svam_tetmesh *m, const double *u, size_t t)
{
    frame f;
    return tet_frame(m, u, t, &f) ? f.gn : 0.0;
}

static double barycentric(const frame *f, int i, const double x[3])
{
    double d[3] = {x[0] - f->p0[0], x[1] - f->p0[1], x[2] - f->p0[2]};
    double l = f->G[i][0] * d[0] + f->G[i][1] * d[1] + f->G[i][2] * d[2];
    return i == 0 ? 1.0 + l : l;
}

typedef struct tracer {
    const svam_tetmesh *m;
    const double *u;
    const double *lev;
    size_t nlev;
    const uint32_t *nb;
    const double *weight;
    const uint8_t *whole;
    const svam_mesh *outline;
    double max_length;
} tracer;

/* Distance from x (in tet t, band j) along the straight line x + τ·dir to where u leaves
 * band j (below its lower level or at its upper one), walking the tets the line crosses
 * through their exit faces, or (first band, downwards) to where the mesh ends on the
 * component. On the last band the line crosses the ridge u = 1 of a cell wall and ends
 * where u falls below the last level in the neighbouring cell: the two halves of one
 * layer. -1 (no chord of the layer) when the line leaves the measured region first (it
 * enters a tet of weight 0, no part of it inside the outline, or reaches the box), needs
 * too many steps (it runs along an edge and circles it) or grows longer than
 * max_length. */
static double trace(const tracer *tr, const double x0[3], size_t t, uint32_t j,
                    const double d[3], int *cut)
{
    double x[3], dist = 0;
    double lo = j > 0 ? tr->lev[j - 1] : -HUGE_VAL, hi = j < tr->nlev ? tr->lev[j] : HUGE_VAL;
    int steps, i;
    memcpy(x, x0, sizeof x);
    for (steps = 0; steps < MAX_STEPS; steps++) {
        const uint32_t *q = tr->m->T + 4 * t;
        frame f;
        double ux = 0, rate_u, tau_band = HUGE_VAL, tau_exit = HUGE_VAL, lam[4];
        int exit_face = -1;
        uint32_t next;
        if (!tet_frame(tr->m, tr->u, t, &f))
            return -1;
        for (i = 0; i < 4; i++) {
            lam[i] = barycentric(&f, i, x);
            lam[i] = lam[i] < 0 ? 0 : lam[i];
            ux += lam[i] * tr->u[q[i]];
        }
        rate_u = f.g[0] * d[0] + f.g[1] * d[1] + f.g[2] * d[2];
        if (rate_u > 0 && hi < HUGE_VAL)
            tau_band = (hi - ux) / rate_u;
        else if (rate_u < 0 && lo > -HUGE_VAL)
            tau_band = (lo - ux) / rate_u;
        tau_band = tau_band < 0 ? 0 : tau_band;
        for (i = 0; i < 4; i++) {
            double rate = f.G[i][0] * d[0] + f.G[i][1] * d[1] + f.G[i][2] * d[2];
            if (rate < 0 && -lam[i] / rate < tau_exit)
                tau_exit = -lam[i] / rate, exit_face = i;
        }
        if (tau_band <= tau_exit || exit_face < 0)
            return tau_band < HUGE_VAL ? dist + tau_band : dist;
        dist += tau_exit;
        if (dist > tr->max_length)
            return -1;
        for (i = 0; i < 3; i++)
            x[i] += tau_exit * d[i];
        next = tr->nb[4 * t + (size_t)exit_face];
        if (next == SVAM_LAYERS_NO_TET && j == 0 && rate_u < 0)
            return dist; /* the first layer ends on its component */
        if (next == SVAM_LAYERS_NO_TET || !(tr->weight[next] > 0))
            return -1; /* the layer goes on beyond what is measured */
        t = next;
        if (tr->whole && !tr->whole[t])
            *cut = 1;
    }
    return -1;
}

/* 1 if both ends of the chord x − down·d .. x + up·d lie inside the outline (winding
 * number): a chord that crosses the outline is not a chord of the kept layer. */
static int chord_inside(const tracer *tr, const double x[3], const double d[3], double up,
                        double down)
{
    double a[3], b[3];
    int i;
    if (!tr->outline)
        return 1;
    for (i = 0; i < 3; i++)
        a[i] = x[i] + up * d[i], b[i] = x[i] - down * d[i];
    return svam_mesh_winding_number(tr->outline, a) >= 0.5 &&
           svam_mesh_winding_number(tr->outline, b) >= 0.5;
}

/* The thickness at x: the shortest chord of the layer through x (both ways along a
 * direction) among ∇u and two cones of 8 directions at 20° and 40° around it. Along ∇u
 * alone, a layer that bends (two halves meeting at a cell wall at an angle, a layer
 * wrapping a corner) would measure longer than it is thick; a slab's shortest chord is
 * its thickness. -1 when no chord could be measured. */
static double thickness_at(const tracer *tr, const double x[3], size_t t, uint32_t j,
                           const double g[3])
{
    double a[3], b[3], best = HUGE_VAL;
    int ring, k, i;
    /* a, b: unit vectors orthogonal to g */
    if (fabs(g[0]) < 0.6)
        a[0] = 0, a[1] = g[2], a[2] = -g[1];
    else
        a[0] = -g[2], a[1] = 0, a[2] = g[0];
    {
        double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        for (i = 0; i < 3; i++)
            a[i] /= n;
    }
    b[0] = g[1] * a[2] - g[2] * a[1], b[1] = g[2] * a[0] - g[0] * a[2],
    b[2] = g[0] * a[1] - g[1] * a[0];
    for (ring = 0; ring < RINGS; ring++)
        for (k = 0; k < (ring ? 8 : 1); k++) {
            double th = ring * 20.0 * 3.14159265358979323846 / 180.0;
            double ph = (k + 0.5 * (ring & 1)) * 3.14159265358979323846 / 4.0;
            double d[3], back[3], up, down;
            for (i = 0; i < 3; i++) {
                d[i] = cos(th) * g[i] + sin(th) * (cos(ph) * a[i] + sin(ph) * b[i]);
                back[i] = -d[i];
            }
            int cut = tr->whole && !tr->whole[t];
            up = trace(tr, x, t, j, d, &cut);
            down = up < 0 ? -1 : trace(tr, x, t, j, back, &cut);
            if (up >= 0 && down >= 0 && up + down < best &&
                (!cut || chord_inside(tr, x, d, up, down)))
                best = up + down;
        }
    return best < HUGE_VAL ? best : -1;
}

typedef struct sample {
    double thickness, weight;
} sample;

static int by_thickness(const void *a, const void *b)
{
    double x = ((const sample *)a)->thickness, y = ((const sample *)b)->thickness;
    return x < y ? -1 : x > y;
}

/* The smallest thickness below which the fraction q of the weight lies. */
static double percentile(const sample *s, size_t n, double total, double q)
{
    double cum = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        cum += s[i].weight;
        if (cum >= q * total)
            return s[i].thickness;
    }
    return n ? s[n - 1].thickness : 0;
}

static void summarize(sample *s, size_t n, svam_layers_thickness *out)
{
    double total = 0, moment = 0;
    size_t i;
    memset(out, 0, sizeof *out);
    if (!n)
        return;
    qsort(s, n, sizeof *s, by_thickness);
    for (i = 0; i < n; i++)
        total += s[i].weight, moment += s[i].weight * s[i].thickness;
    out->samples = n;
    out->mean = total > 0 ? moment / total : 0;
    out->volume = total;
    out->p1 = percentile(s, n, total, 0.01);
    out->p5 = percentile(s, n, total, 0.05);
    out->p50 = percentile(s, n, total, 0.50);
    out->p95 = percentile(s, n, total, 0.95);
    out->max = s[n - 1].thickness;
}

/* A point of tet t (corners q) where u = level: the mean of the points where the level
 * crosses the tet's edges (a convex combination, so inside the tet). */
static void point_on_level(const svam_tetmesh *m, const uint32_t *q, const double *u,
                           double level, double x[3])
{
    static const uint8_t ends[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
    double sum[3] = {0, 0, 0};
    int e, k, n = 0;
    for (e = 0; e < 6; e++) {
        uint32_t a = q[ends[e][0]], b = q[ends[e][1]];
        double fa = u[a], fb = u[b], w;
        if (!((fa <= level && level <= fb) || (fb <= level && level <= fa)) || fa == fb)
            continue;
        w = (level - fa) / (fb - fa);
        for (k = 0; k < 3; k++)
            sum[k] += m->V[3 * (size_t)a + k] +
                      w * (m->V[3 * (size_t)b + k] - m->V[3 * (size_t)a + k]);
        n++;
    }
    for (k = 0; k < 3; k++) /* no crossing (u constant): the centroid */
        x[k] = n ? sum[k] / n
                 : 0.25 * (m->V[3 * (size_t)q[0] + k] + m->V[3 * (size_t)q[1] + k] +
                           m->V[3 * (size_t)q[2] + k] + m->V[3 * (size_t)q[3] + k]);
}

/* The samples of one tet: one per band the tet meets, from a point of the tet in the
 * middle of the band's part of the tet's range of u, weighted by the band's share of
 * the tet's weight (the exact volume fraction of a linear function): a tet larger than
 * the layers gives each of them its own volume. */
static void sample_tet(const tracer *tr, size_t t, const frame *f, double scale,
                       sample *smp[2], size_t cnt[2], size_t *lost)
{
    const svam_tetmesh *m = tr->m;
    const uint32_t *q = m->T + 4 * t;
    double fv[4], lo = HUGE_VAL, hi = -HUGE_VAL, g[3];
    uint32_t j = 0;
    int k;
    for (k = 0; k < 4; k++) {
        fv[k] = tr->u[q[k]];
        lo = fv[k] < lo ? fv[k] : lo;
        hi = fv[k] > hi ? fv[k] : hi;
    }
    for (k = 0; k < 3; k++)
        g[k] = f->g[k] / f->gn;
    while (j < tr->nlev && tr->lev[j] <= lo) /* a value on a level counts as above it */
        j++;
    for (; j <= tr->nlev && (j == 0 || tr->lev[j - 1] < hi); j++) {
        double a = j > 0 && tr->lev[j - 1] > lo ? tr->lev[j - 1] : lo;
        double b = j < tr->nlev && tr->lev[j] < hi ? tr->lev[j] : hi, x[3], share, thick;
        int mat = SVAM_LAYERS_BAND_MATERIAL(j) - 1;
        share = svam_layers_fraction_below(fv, b) - svam_layers_fraction_below(fv, a);
        if (!(share > 0))
            continue;
        point_on_level(m, q, tr->u, 0.5 * (a + b), x);
        thick = thickness_at(tr, x, t, j, g);
        if (thick < 0 || thick > tr->max_length) {
            (*lost)++;
            continue;
        }
        smp[mat][cnt[mat]].thickness = thick;
        smp[mat][cnt[mat]].weight = share * tr->weight[t] * scale;
        cnt[mat]++;
    }
}

svam_status svam_layers_measure_thickness(svam_ctx *ctx, const svam_tetmesh *m, const double *u,
                                          const double *levels, size_t nlevels,
                                          const double *weight, const uint8_t *whole,
                                          const svam_mesh *outline, const uint32_t *neighbors,
                                          double max_length, svam_layers_thickness out[2],
                                          size_t *dropped)
{
    tracer tr;
    uint32_t *own_nb = NULL;
    sample *smp[2] = {NULL, NULL};
    size_t cnt[2] = {0, 0}, cap[2], t, i, lost = 0, weighted = 0, traced = 0;
    double total = 0, rate;
    svam_status st;
    memset(out, 0, 2 * sizeof *out);
    if (dropped)
        *dropped = 0;
    if (!weight || (nlevels && !levels))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "layer thickness: NULL weights or levels");
    if ((st = svam__layers_check_input(ctx, m, u)))
        return st;
    for (i = 1; i < nlevels; i++)
        if (!(levels[i] > levels[i - 1]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "layer thickness: levels %zu and %zu "
                              "are not ascending", i - 1, i);
    if (!neighbors) {
        if ((st = svam_layers_tet_neighbors(ctx, m, &own_nb)))
            return st;
        neighbors = own_nb;
    }
    for (t = 0; t < m->nt; t++)
        if (weight[t] > 0)
            weighted++, total += weight[t];
    /* More weighted tets than SAMPLE_TETS: tet t is traced with probability
       p = min(1, SAMPLE_TETS·weight/total) (proportional to its volume, so the thick and
       the thin layers are drawn as often as they fill), and its samples weigh 1/p more
       (Horvitz–Thompson): every percentile stays an unbiased estimate of the volume's. */
    rate = weighted > SAMPLE_TETS && total > 0 ? SAMPLE_TETS / total : HUGE_VAL;
    /* room for the tets expected to be traced (the arrays grow when more are) */
    cap[0] = cap[1] = (weighted < SAMPLE_TETS ? weighted : SAMPLE_TETS) + nlevels + 1;
    smp[0] = (sample *)svam__malloc_array(ctx, cap[0], sizeof(sample));
    smp[1] = (sample *)svam__malloc_array(ctx, cap[1], sizeof(sample));
    if (!smp[0] || !smp[1]) {
        st = svam__nomem(ctx, "layer thickness samples");
        goto done;
    }
    tr.m = m, tr.u = u, tr.lev = levels, tr.nlev = nlevels, tr.nb = neighbors;
    tr.weight = weight;
    tr.whole = whole;
    tr.outline = outline;
    tr.max_length = max_length > 0 ? max_length : HUGE_VAL;
    for (t = 0; t < m->nt; t++) {
        double quality, p;
        frame f;
        if (!(weight[t] > 0))
            continue;
        p = weight[t] * rate < 1.0 ? weight[t] * rate : 1.0;
        if (p < 1.0 && unit_hash(t) >= p)
            continue;
        if (!tet_frame_q(m, u, t, &f, &quality) || quality < FLAT_QUALITY || !(f.gn > 0)) {
            lost++;
            continue;
        }
        if (cnt[0] + nlevels + 1 > cap[0] || cnt[1] + nlevels + 1 > cap[1]) {
            for (i = 0; i < 2; i++)
                if (cnt[i] + nlevels + 1 > cap[i]) {
                    size_t want = 2 * cap[i] + nlevels + 1;
                    sample *grown = (sample *)svam__realloc_array(ctx, smp[i], want, sizeof(sample));
                    if (!grown) {
                        st = svam__nomem(ctx, "layer thickness samples");
                        goto done;
                    }
                    smp[i] = grown, cap[i] = want;
                }
        }
        sample_tet(&tr, t, &f, 1.0 / p, smp, cnt, &lost);
        /* a traced tet costs up to 66 line walks: ask about cancellation every 256 */
        if ((++traced & 255) == 0 &&
            (st = svam__progress(ctx, "layers", (double)t / (double)m->nt)))
            goto done;
    }
    summarize(smp[0], cnt[0], &out[0]);
    summarize(smp[1], cnt[1], &out[1]);
    if (dropped)
        *dropped = lost;
    st = SVAM_OK;
done:
    svam__free(ctx, smp[0]);
    svam__free(ctx, smp[1]);
    svam__free(ctx, own_nb);
    return st;
}
