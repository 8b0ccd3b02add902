/* em/slabs.c — exact even/odd supermodes of symmetric layered slab couplers for the
 * H-out-of-plane (TM) polarisation, and the coupler's exact coupling length.
 * Based on: the transfer-matrix method for planar multilayer waveguides (Yeh, Optical
 * Waves in Layered Media, ch. 11), Bloch waves of a periodic stack for its semi-infinite
 * outside, and coupled-mode theory's L_c = λ0 / (2 (n_even − n_odd)). */
#include "em/internal.h"
#include <math.h>

/* State (H, F) with F = H'/εy, carried across one slab at propagation constant β². */
static void slab_transfer(const svam_em_slab *s, long double beta2, long double k02,
                          long double m[4])
{
    long double ex = s->eps_x, ey = s->eps_y, d = s->thickness;
    long double q = (ey / ex) * (beta2 - k02 * ex);
    if (q > 0) {
        long double k = sqrtl(q), c = coshl(k * d), sh = sinhl(k * d);
        m[0] = c;  m[1] = ey * sh / k;  m[2] = k * sh / ey;  m[3] = c;
    } else if (q < 0) {
        long double k = sqrtl(-q), c = cosl(k * d), sn = sinl(k * d);
        m[0] = c;  m[1] = ey * sn / k;  m[2] = -k * sn / ey;  m[3] = c;
    } else {
        m[0] = 1;  m[1] = ey * d;  m[2] = 0;  m[3] = 1;
    }
}

static void apply(const long double m[4], long double *h, long double *f)
{
    long double a = m[0] * *h + m[1] * *f, b = m[2] * *h + m[3] * *f;
    /* Rescale: only the direction of the state matters, and cosh grows fast. */
    long double n = fabsl(a) + fabsl(b);
    if (n > 0) {
        a /= n;
        b /= n;
    }
    *h = a;
    *f = b;
}

/* Dispersion function of one parity at n; *valid = 0 where the outside does not decay. */
static long double dispersion(const svam_em_stack *st, long double n, long double k0,
                              int odd, int *valid)
{
    long double k02 = k0 * k0, beta2 = n * n * k02;
    long double h = odd ? 0 : 1, f = odd ? 1 : 0, m[4];
    size_t i;
    *valid = 1;
    for (i = 0; i < st->n_inner; i++) {
        slab_transfer(&st->inner[i], beta2, k02, m);
        apply(m, &h, &f);
    }
    if (st->n_period == 0) {
        long double ex = st->outer_eps_x, ey = st->outer_eps_y;
        long double q = (ey / ex) * (beta2 - k02 * ex);
        if (q <= 0) {
            *valid = 0;
            return 0;
        }
        return f + sqrtl(q) / ey * h;
    } else {
        /* Unit cell matrix; the decaying Bloch wave is its eigenvector with |λ| < 1. */
        long double c[4] = {1, 0, 0, 1}, t[4], tr, lam;
        for (i = 0; i < st->n_period; i++) {
            slab_transfer(&st->period[i], beta2, k02, m);
            t[0] = m[0] * c[0] + m[1] * c[2];
            t[1] = m[0] * c[1] + m[1] * c[3];
            t[2] = m[2] * c[0] + m[3] * c[2];
            t[3] = m[2] * c[1] + m[3] * c[3];
            c[0] = t[0]; c[1] = t[1]; c[2] = t[2]; c[3] = t[3];
        }
        tr = c[0] + c[3];
        if (fabsl(tr) <= 2) {
            *valid = 0;
            return 0;
        }
        lam = (tr - (tr > 0 ? 1 : -1) * sqrtl(tr * tr - 4)) / 2;
        /* eigenvector (c01, λ − c00): the state must be parallel to it */
        return h * (lam - c[0]) - f * c[1];
    }
}

/* Largest root of one parity's dispersion function in (lo, hi). */
static int largest_root(const svam_em_stack *st, long double lo, long double hi,
                        long double k0, int odd, long double *root)
{
    const int steps = 40000;
    int k, valid_prev = 0, valid;
    long double n_prev = hi, d_prev = 0;
    for (k = 0; k <= steps; k++) {
        long double n = hi - (hi - lo) * k / steps;
        long double d = dispersion(st, n, k0, odd, &valid);
        if (valid && valid_prev && ((d <= 0 && d_prev > 0) || (d >= 0 && d_prev < 0))) {
            long double a = n, b = n_prev, da = d;
            int it;
            for (it = 0; it < 200 && b - a > 0; it++) {
                long double mid = a + (b - a) / 2, dm;
                int vm;
                if (mid <= a || mid >= b)
                    break;
                dm = dispersion(st, mid, k0, odd, &vm);
                if ((dm <= 0) == (da <= 0)) {
                    a = mid;
                    da = dm;
                } else {
                    b = mid;
                }
            }
            *root = a + (b - a) / 2;
            return 1;
        }
        valid_prev = valid;
        n_prev = n;
        d_prev = d;
    }
    return 0;
}

static int slab_ok(const svam_em_slab *s)
{
    return isfinite(s->thickness) && s->thickness > 0 && isfinite(s->eps_x) &&
           s->eps_x > 0 && isfinite(s->eps_y) && s->eps_y > 0;
}

svam_status svam_em_stack_supermodes(svam_ctx *ctx, const svam_em_stack *st,
                                     double wavelength, double *n_even, double *n_odd)
{
    long double k0, hi = 0, lo = 0, re = 0, ro = 0;
    size_t i;
    if (n_even)
        *n_even = 0;
    if (n_odd)
        *n_odd = 0;
    if (!ctx || !st || !(wavelength > 0) || !isfinite(wavelength) ||
        (st->n_inner && !st->inner) || (st->n_period && !st->period))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: stack: invalid argument");
    for (i = 0; i < st->n_inner; i++)
        if (!slab_ok(&st->inner[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "em: stack: inner slab %lu has a non-positive thickness or "
                              "permittivity", (unsigned long)i);
    for (i = 0; i < st->n_period; i++)
        if (!slab_ok(&st->period[i]))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "em: stack: periodic slab %lu has a non-positive thickness "
                              "or permittivity", (unsigned long)i);
    if (st->n_period == 0 && !(st->outer_eps_x > 0 && st->outer_eps_y > 0 &&
                               isfinite(st->outer_eps_x) && isfinite(st->outer_eps_y)))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: stack: outer permittivity not positive");
    /* Guided: oscillating in some slab (n² < max εx), decaying outside. */
    for (i = 0; i < st->n_inner; i++)
        if (st->inner[i].eps_x > hi)
            hi = st->inner[i].eps_x;
    for (i = 0; i < st->n_period; i++)
        if (st->period[i].eps_x > hi)
            hi = st->period[i].eps_x;
    hi = sqrtl(hi);
    lo = st->n_period == 0 ? sqrtl((long double)st->outer_eps_x) : 0;
    k0 = 2 * 3.14159265358979323846264338327950288L / wavelength;
    if (!(hi > lo) || !largest_root(st, lo, hi, k0, 0, &re) ||
        !largest_root(st, lo, hi, k0, 1, &ro))
        return svam__fail(ctx, SVAM_E_NOT_CONVERGED,
                          "em: stack: no guided %s supermode", re > 0 ? "odd" : "even");
    if (n_even)
        *n_even = (double)re;
    if (n_odd)
        *n_odd = (double)ro;
    return SVAM_OK;
}

void svam_em_coupler_init(svam_em_coupler *c, double eps)
{
    c->core_eps = 10;
    c->core_width = 0.15;
    c->gap = 0.3;
    c->cladding = SVAM_EM_UNIFORM;
    c->eps_x = c->eps_y = eps;
    c->eps1 = 10;
    c->eps2 = 2.5;
    c->fill = 0.5;
    c->period = 0.05;
}

svam_status svam__em_check_coupler(svam_ctx *ctx, const svam_em_coupler *c)
{
#define POS(v) (isfinite(v) && (v) > 0)
    if (!c || !POS(c->core_eps) || !POS(c->core_width) || !POS(c->gap))
        return svam__fail(ctx, SVAM_E_INVALID_ARG,
                          "em: coupler: core permittivity, width and gap must be positive");
    if (c->cladding == SVAM_EM_UNIFORM) {
        if (!POS(c->eps_x) || !POS(c->eps_y))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "em: coupler: cladding permittivity must be positive");
    } else if (c->cladding == SVAM_EM_LAYERS) {
        if (!POS(c->eps1) || !POS(c->eps2) || !POS(c->period) || !(c->fill > 0) ||
            !(c->fill < 1))
            return svam__fail(ctx, SVAM_E_INVALID_ARG,
                              "em: coupler: layers need positive eps1, eps2, period and a "
                              "fill in (0,1)");
        if (c->gap / 2 / (c->period * (c->fill < 0.5 ? c->fill : 1 - c->fill)) > 1e6)
            return svam__fail(ctx, SVAM_E_LIMIT, "em: coupler: more than 1e6 stripes in the gap");
    } else {
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: coupler: unknown cladding %d",
                          (int)c->cladding);
    }
#undef POS
    return SVAM_OK;
}

size_t svam__em_gap_stripes(const svam_em_coupler *c, double *thick, int *material)
{
    /* From the core face towards the centre: eps1, eps2, eps1, ... cut at gap/2. */
    double left = c->gap / 2;
    size_t n = 0;
    while (left > 1e-12 * c->gap) {
        int m = (int)(n % 2);
        double t = m == 0 ? c->fill * c->period : (1 - c->fill) * c->period;
        if (t > left)
            t = left;
        if (thick) {
            thick[n] = t;
            material[n] = m;
        }
        left -= t;
        n++;
    }
    return n;
}

svam_status svam_em_coupler_exact(svam_ctx *ctx, const svam_em_coupler *c,
                                  double *coupling_length, double *n_even, double *n_odd)
{
    svam_em_slab *inner = NULL, period[2];
    svam_em_stack st;
    double ne = 0, no = 0, *thick = NULL;
    int *mat = NULL;
    size_t n = 1, k;
    svam_status s;
    if (coupling_length)
        *coupling_length = 0;
    if ((s = svam__em_check_coupler(ctx, c)) != SVAM_OK)
        return s;
    if (c->cladding == SVAM_EM_LAYERS)
        n = svam__em_gap_stripes(c, NULL, NULL);
    inner = (svam_em_slab *)svam__malloc_array(ctx, n + 1, sizeof *inner);
    thick = (double *)svam__malloc_array(ctx, n, sizeof *thick);
    mat = (int *)svam__malloc_array(ctx, n, sizeof *mat);
    if (!inner || !thick || !mat) {
        svam__free(ctx, inner);
        svam__free(ctx, thick);
        svam__free(ctx, mat);
        return svam__nomem(ctx, "em: coupler stack");
    }
    st.period = NULL;
    st.n_period = 0;
    if (c->cladding == SVAM_EM_LAYERS) {
        svam__em_gap_stripes(c, thick, mat);
        for (k = 0; k < n; k++) { /* centre outwards = the core-face list reversed */
            double e = mat[n - 1 - k] ? c->eps2 : c->eps1;
            inner[k].thickness = thick[n - 1 - k];
            inner[k].eps_x = inner[k].eps_y = e;
        }
        period[0].thickness = c->fill * c->period;
        period[0].eps_x = period[0].eps_y = c->eps1;
        period[1].thickness = (1 - c->fill) * c->period;
        period[1].eps_x = period[1].eps_y = c->eps2;
        st.period = period;
        st.n_period = 2;
        st.outer_eps_x = st.outer_eps_y = 0;
    } else {
        inner[0].thickness = c->gap / 2;
        inner[0].eps_x = c->eps_x;
        inner[0].eps_y = c->eps_y;
        st.outer_eps_x = c->eps_x;
        st.outer_eps_y = c->eps_y;
    }
    inner[n].thickness = c->core_width;
    inner[n].eps_x = inner[n].eps_y = c->core_eps;
    st.inner = inner;
    st.n_inner = n + 1;
    s = svam_em_stack_supermodes(ctx, &st, 1.0, &ne, &no);
    svam__free(ctx, inner);
    svam__free(ctx, thick);
    svam__free(ctx, mat);
    if (s != SVAM_OK)
        return s;
    if (n_even)
        *n_even = ne;
    if (n_odd)
        *n_odd = no;
    if (coupling_length)
        *coupling_length = ne > no ? 1.0 / (2 * (ne - no)) : INFINITY;
    return SVAM_OK;
}
