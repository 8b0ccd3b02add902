/* em/blocks.c — direct solution of the block-tridiagonal FDFD system: Schur complements
 * row by row, reused where the structure repeats, as the preconditioner of GMRES.
 * Based on: block LU (block Thomas) factorisation; the observation behind sweeping
 * preconditioners (Engquist & Ying 2011) that along a uniform guide the complement is
 * the outgoing half-space map and stops changing; restarted GMRES (Saad & Schultz 1986)
 * with right preconditioning and complex Givens rotations. */
#include "em/internal.h"
#include <math.h>
#include <string.h>

/* Relative change below which a complement counts as settled along identical rows.
 * Along a guide the change decays slowly (grazing waves that the absorbers take in
 * late), so this is loose: GMRES needs 5-10 iterations with it on the coupler, and a
 * tighter value costs more inversions than it saves iterations (measured). */
#define EM_SETTLED 3e-4
#define EM_TOLERANCE 1e-9
#define EM_MAX_ITERATIONS 60
#define EM_RESTART 12

/* The factorisation: per row the index of its inverse complement. */
typedef struct factor {
    size_t nx, ny;
    size_t *which;      /* #ny: row j uses inverse g[which[j]] */
    em_cplx **g;        /* #count dense nx×nx inverses (row-major) */
    size_t count, cap;
} factor;

static void factor_free(svam_ctx *ctx, factor *f)
{
    size_t k;
    for (k = 0; k < f->count; k++)
        svam__free(ctx, f->g[k]);
    svam__free(ctx, f->g);
    svam__free(ctx, f->which);
    memset(f, 0, sizeof *f);
}

/* In-place Gauss–Jordan inversion with partial pivoting; 0 if singular. */
static int invert(em_cplx *a, size_t n, size_t *piv)
{
    size_t k, r, c;
    for (k = 0; k < n; k++) {
        size_t p = k;
        double best = cabs(a[k * n + k]);
        em_cplx inv;
        double *rk;
        for (r = k + 1; r < n; r++) {
            double v = cabs(a[r * n + k]);
            if (v > best) {
                best = v;
                p = r;
            }
        }
        if (!(best > 0) || !isfinite(best))
            return 0;
        piv[k] = p;
        if (p != k)
            for (c = 0; c < n; c++) {
                em_cplx t = a[k * n + c];
                a[k * n + c] = a[p * n + c];
                a[p * n + c] = t;
            }
        inv = 1 / a[k * n + k];
        a[k * n + k] = 1;
        for (c = 0; c < n; c++)
            a[k * n + c] *= inv;
        rk = (double *)(a + k * n);
        for (r = 0; r < n; r++) {
            double *rr, fr, fi;
            if (r == k)
                continue;
            rr = (double *)(a + r * n);
            fr = rr[2 * k];
            fi = rr[2 * k + 1];
            if (fr == 0 && fi == 0)
                continue;
            rr[2 * k] = 0;
            rr[2 * k + 1] = 0;
            for (c = 0; c < n; c++) {
                double xr = rk[2 * c], xi = rk[2 * c + 1];
                rr[2 * c] -= fr * xr - fi * xi;
                rr[2 * c + 1] -= fr * xi + fi * xr;
            }
        }
    }
    for (k = n; k-- > 0;)
        if (piv[k] != k)
            for (r = 0; r < n; r++) {
                em_cplx t = a[r * n + k];
                a[r * n + k] = a[r * n + piv[k]];
                a[r * n + piv[k]] = t;
            }
    return 1;
}

/* y = G x, G dense n×n row-major. */
static void dense_apply(const em_cplx *g, size_t n, const em_cplx *x, em_cplx *y)
{
    const double *xv = (const double *)x;
    size_t r, c;
    for (r = 0; r < n; r++) {
        const double *gr = (const double *)(g + r * n);
        double sr = 0, si = 0;
        for (c = 0; c < n; c++) {
            sr += gr[2 * c] * xv[2 * c] - gr[2 * c + 1] * xv[2 * c + 1];
            si += gr[2 * c] * xv[2 * c + 1] + gr[2 * c + 1] * xv[2 * c];
        }
        y[r] = sr + I * si;
    }
}

/* y = L_j x (row j's unknowns from row j-1's), or its transpose. */
void svam__em_coupling_apply(const em_system *s, size_t j, int transpose, const em_cplx *x,
                             em_cplx *y)
{
    size_t nx = s->nx, i, o = j * nx;
    for (i = 0; i < nx; i++)
        y[i] = s->ey[o + i] * x[i];
    if (!s->ep)
        return;
    for (i = 0; i < nx; i++) {
        /* L[i][i+1] = ep[o+i], L[i][i-1] = em[o+i] */
        if (!transpose) {
            if (i + 1 < nx)
                y[i] += s->ep[o + i] * x[i + 1];
            if (i > 0)
                y[i] += s->em[o + i] * x[i - 1];
        } else {
            if (i > 0)
                y[i] += s->ep[o + i - 1] * x[i - 1];
            if (i + 1 < nx)
                y[i] += s->em[o + i + 1] * x[i + 1];
        }
    }
}

/* Equal to rounding (uniform edges built by arithmetic differ in the last bits). */
static int same_values(const em_cplx *a, const em_cplx *b, size_t n)
{
    size_t k;
    for (k = 0; k < n; k++)
        if (cabs(a[k] - b[k]) > 1e-10 * (cabs(a[k]) + cabs(b[k])))
            return 0;
    return 1;
}

static int rows_equal(const em_system *s, size_t j, size_t k)
{
    size_t nx = s->nx;
    if (!same_values(s->d + j * nx, s->d + k * nx, nx) ||
        !same_values(s->ex + j * nx, s->ex + k * nx, nx) ||
        !same_values(s->ey + j * nx, s->ey + k * nx, nx))
        return 0;
    if (s->ep && (!same_values(s->ep + j * nx, s->ep + k * nx, nx) ||
                  !same_values(s->em + j * nx, s->em + k * nx, nx)))
        return 0;
    return 1;
}

/* S = D_j − L_j G L_jᵀ into out (dense); G NULL for row 0. tmp: nx×nx scratch. */
static void complement(const em_system *s, size_t j, const em_cplx *g, em_cplx *out,
                       em_cplx *tmp)
{
    size_t nx = s->nx, o = j * nx, a, b;
    memset(out, 0, nx * nx * sizeof *out);
    if (g) {
        const em_cplx *ey = s->ey + o, *ep = s->ep ? s->ep + o : NULL;
        const em_cplx *em = s->em ? s->em + o : NULL;
        /* tmp = L G */
        for (a = 0; a < nx; a++) {
            for (b = 0; b < nx; b++) {
                em_cplx v = ey[a] * g[a * nx + b];
                if (ep && a + 1 < nx)
                    v += ep[a] * g[(a + 1) * nx + b];
                if (em && a > 0)
                    v += em[a] * g[(a - 1) * nx + b];
                tmp[a * nx + b] = v;
            }
        }
        /* out = −tmp Lᵀ: (tmp Lᵀ)[a][b] = Σ_c tmp[a][c] L[b][c] */
        for (a = 0; a < nx; a++) {
            for (b = 0; b < nx; b++) {
                em_cplx v = tmp[a * nx + b] * ey[b];
                if (ep && b + 1 < nx)
                    v += tmp[a * nx + b + 1] * ep[b];
                if (em && b > 0)
                    v += tmp[a * nx + b - 1] * em[b];
                out[a * nx + b] = -v;
            }
        }
    }
    for (a = 0; a < nx; a++) {
        out[a * nx + a] += s->d[o + a];
        if (a + 1 < nx) {
            out[a * nx + a + 1] += s->ex[o + a];
            out[(a + 1) * nx + a] += s->ex[o + a];
        }
    }
}

static double max_abs(const em_cplx *a, size_t n)
{
    double m = 0;
    size_t k;
    for (k = 0; k < n; k++) {
        double v = fabs(creal(a[k])) + fabs(cimag(a[k]));
        if (v > m)
            m = v;
    }
    return m;
}

static double max_diff(const em_cplx *a, const em_cplx *b, size_t n)
{
    double m = 0;
    size_t k;
    for (k = 0; k < n; k++) {
        double v = fabs(creal(a[k] - b[k])) + fabs(cimag(a[k] - b[k]));
        if (v > m)
            m = v;
    }
    return m;
}

static svam_status factorise(svam_ctx *ctx, const em_system *s, int reuse, factor *f)
{
    size_t nx = s->nx, ny = s->ny, nn = nx * nx, j;
    em_cplx *prev = NULL, *tmp = NULL, *cur = NULL;
    size_t *piv = NULL;
    int settled = 0, have_prev = 0;
    svam_status st = SVAM_OK;
    memset(f, 0, sizeof *f);
    f->nx = nx;
    f->ny = ny;
    f->which = (size_t *)svam__malloc_array(ctx, ny, sizeof *f->which);
    prev = (em_cplx *)svam__malloc_array(ctx, nn, sizeof *prev);
    tmp = (em_cplx *)svam__malloc_array(ctx, nn, sizeof *tmp);
    piv = (size_t *)svam__malloc_array(ctx, nx, sizeof *piv);
    if (!f->which || !prev || !tmp || !piv) {
        st = svam__nomem(ctx, "em: factorisation");
        goto done;
    }
    for (j = 0; j < ny; j++) {
        int same = reuse && j > 0 && rows_equal(s, j, j - 1);
        if (same && settled) {
            f->which[j] = f->which[j - 1];
            continue;
        }
        settled = 0;
        if (f->count == f->cap) {
            size_t cap = f->cap ? 2 * f->cap : 16;
            em_cplx **g = (em_cplx **)svam__realloc_array(ctx, f->g, cap, sizeof *g);
            if (!g) {
                st = svam__nomem(ctx, "em: factorisation");
                goto done;
            }
            f->g = g;
            f->cap = cap;
        }
        cur = (em_cplx *)svam__malloc_array(ctx, nn, sizeof *cur);
        if (!cur) {
            st = svam__nomem(ctx, "em: Schur complement");
            goto done;
        }
        complement(s, j, j > 0 ? f->g[f->which[j - 1]] : NULL, cur, tmp);
        /* Settled: identical rows and a complement that no longer changes. */
        if (same && have_prev && max_diff(cur, prev, nn) <= EM_SETTLED * max_abs(cur, nn))
            settled = 1;
        memcpy(prev, cur, nn * sizeof *cur);
        have_prev = 1;
        if (!invert(cur, nx, piv)) {
            svam__free(ctx, cur);
            st = svam__fail(ctx, SVAM_E_NOT_CONVERGED, "em: singular Schur complement at row "
                            "%lu (a resonant or unbounded domain?)", (unsigned long)j);
            goto done;
        }
        f->g[f->count] = cur;
        f->which[j] = f->count++;
        if ((st = svam__progress(ctx, "em", (double)j / (double)ny)) != SVAM_OK)
            goto done;
    }
done:
    svam__free(ctx, prev);
    svam__free(ctx, tmp);
    svam__free(ctx, piv);
    if (st != SVAM_OK)
        factor_free(ctx, f);
    return st;
}

/* h = M⁻¹ b with the factorisation (exact where no complement was reused). */
static void factor_solve(const em_system *s, const factor *f, const em_cplx *b, em_cplx *h,
                         em_cplx *t1, em_cplx *t2)
{
    size_t nx = s->nx, ny = s->ny, j, i;
    /* forward: w_j = b_j − L_j G_{j−1} w_{j−1}; keep v_j = G_j w_j in h */
    for (j = 0; j < ny; j++) {
        em_cplx *w = t1;
        memcpy(w, b + j * nx, nx * sizeof *w);
        if (j > 0) {
            svam__em_coupling_apply(s, j, 0, h + (j - 1) * nx, t2);
            for (i = 0; i < nx; i++)
                w[i] -= t2[i];
        }
        dense_apply(f->g[f->which[j]], nx, w, h + j * nx);
    }
    /* back: x_j = v_j − G_j L_{j+1}ᵀ x_{j+1} */
    for (j = ny - 1; j-- > 0;) {
        svam__em_coupling_apply(s, j + 1, 1, h + (j + 1) * nx, t1);
        dense_apply(f->g[f->which[j]], nx, t1, t2);
        for (i = 0; i < nx; i++)
            h[j * nx + i] -= t2[i];
    }
}

static double norm2(const em_cplx *v, size_t n)
{
    double s = 0;
    size_t k;
    for (k = 0; k < n; k++)
        s += creal(v[k]) * creal(v[k]) + cimag(v[k]) * cimag(v[k]);
    return sqrt(s);
}

static em_cplx dot(const em_cplx *a, const em_cplx *b, size_t n)
{
    em_cplx s = 0;
    size_t k;
    for (k = 0; k < n; k++)
        s += conj(a[k]) * b[k];
    return s;
}

/* Right-preconditioned restarted GMRES on A h = b from the h given, M⁻¹ the
 * factorisation. v: (EM_RESTART+1) vectors of n; z, t1, t2 scratch. Returns the final
 * relative residual; *iters counts preconditioned products. */
static double gmres(const em_system *s, const factor *f, const em_cplx *b, em_cplx *h,
                    em_cplx *v, em_cplx *z, em_cplx *t1, em_cplx *t2, size_t *iters)
{
    size_t n = s->nx * s->ny, k, i, q, done = 0;
    double bn = norm2(b, n), rn = 0;
    em_cplx hh[(EM_RESTART + 1) * EM_RESTART], g[EM_RESTART + 1], cs[EM_RESTART],
        sn[EM_RESTART], y[EM_RESTART];
    if (!(bn > 0)) {
        memset(h, 0, n * sizeof *h);
        *iters = 0;
        return 0;
    }
    for (;;) {
        double beta;
        svam__em_apply(s, h, v);
        for (q = 0; q < n; q++)
            v[q] = b[q] - v[q];
        beta = norm2(v, n);
        rn = beta / bn;
        if (!(rn > EM_TOLERANCE) || done >= EM_MAX_ITERATIONS || !isfinite(rn))
            break;
        for (q = 0; q < n; q++)
            v[q] /= beta;
        memset(g, 0, sizeof g);
        g[0] = beta;
        for (k = 0; k < EM_RESTART && done < EM_MAX_ITERATIONS; k++, done++) {
            em_cplx *w = v + (k + 1) * n;
            double wn;
            factor_solve(s, f, v + k * n, z, t1, t2);
            svam__em_apply(s, z, w);
            for (i = 0; i <= k; i++) { /* modified Gram–Schmidt */
                em_cplx c = dot(v + i * n, w, n);
                hh[i * EM_RESTART + k] = c;
                for (q = 0; q < n; q++)
                    w[q] -= c * v[i * n + q];
            }
            wn = norm2(w, n);
            hh[(k + 1) * EM_RESTART + k] = wn;
            if (wn > 0)
                for (q = 0; q < n; q++)
                    w[q] /= wn;
            for (i = 0; i < k; i++) { /* earlier rotations */
                em_cplx a = hh[i * EM_RESTART + k], c2 = hh[(i + 1) * EM_RESTART + k];
                hh[i * EM_RESTART + k] = cs[i] * a + sn[i] * c2;
                hh[(i + 1) * EM_RESTART + k] = -conj(sn[i]) * a + cs[i] * c2;
            }
            {
                em_cplx a = hh[k * EM_RESTART + k], c2 = hh[(k + 1) * EM_RESTART + k];
                double r = sqrt(creal(a * conj(a)) + creal(c2 * conj(c2)));
                if (cabs(a) > 0) {
                    cs[k] = cabs(a) / r;
                    sn[k] = (a / cabs(a)) * conj(c2) / r;
                } else {
                    cs[k] = 0;
                    sn[k] = conj(c2) / r;
                }
                hh[k * EM_RESTART + k] = cs[k] * a + sn[k] * c2;
                hh[(k + 1) * EM_RESTART + k] = 0;
                g[k + 1] = -conj(sn[k]) * g[k];
                g[k] = cs[k] * g[k];
            }
            if (cabs(g[k + 1]) <= 0.5 * EM_TOLERANCE * bn || wn == 0) {
                k++;
                done++;
                break;
            }
        }
        /* y = H⁻¹ g, h += M⁻¹ (V y) */
        for (i = k; i-- > 0;) {
            em_cplx t = g[i];
            size_t j;
            for (j = i + 1; j < k; j++)
                t -= hh[i * EM_RESTART + j] * y[j];
            y[i] = t / hh[i * EM_RESTART + i];
        }
        memset(z, 0, n * sizeof *z);
        for (i = 0; i < k; i++)
            for (q = 0; q < n; q++)
                z[q] += y[i] * v[i * n + q];
        factor_solve(s, f, z, v, t1, t2);
        for (q = 0; q < n; q++)
            h[q] += v[q];
    }
    *iters = done;
    return rn;
}

svam_status svam__em_solve_system(svam_ctx *ctx, const em_system *s, const em_cplx *b,
                                  em_cplx *h, svam_em_stats *stats)
{
    size_t n = s->nx * s->ny, iters = 0;
    factor f;
    em_cplx *v = NULL, *z = NULL, *t1 = NULL, *t2 = NULL;
    double rn = 0;
    svam_status st;
    int reuse;
    memset(&f, 0, sizeof f);
    v = (em_cplx *)svam__malloc_array(ctx, n, (EM_RESTART + 1) * sizeof *v);
    z = (em_cplx *)svam__malloc_array(ctx, n, sizeof *z);
    t1 = (em_cplx *)svam__malloc_array(ctx, s->nx, sizeof *t1);
    t2 = (em_cplx *)svam__malloc_array(ctx, s->nx, sizeof *t2);
    if (!v || !z || !t1 || !t2) {
        st = svam__nomem(ctx, "em: solve vectors");
        goto done;
    }
    /* Reusing settled complements first; if GMRES on that does not converge (coarse
     * rows along a guide), the exact factorisation of every row. */
    for (reuse = 1; reuse >= 0; reuse--) {
        if ((st = factorise(ctx, s, reuse, &f)) != SVAM_OK)
            goto done;
        factor_solve(s, &f, b, h, t1, t2);
        rn = gmres(s, &f, b, h, v, z, t1, t2, &iters);
        if (stats) {
            stats->complements = f.count;
            stats->iterations = iters;
            stats->residual = rn;
        }
        if (rn <= EM_TOLERANCE || f.count == s->ny)
            break;
        factor_free(ctx, &f);
    }
    if (!(rn <= EM_TOLERANCE))
        st = svam__fail(ctx, SVAM_E_NOT_CONVERGED, "em: GMRES stopped at residual %.3g "
                        "after %lu iterations", rn, (unsigned long)iters);
done:
    svam__free(ctx, v);
    svam__free(ctx, z);
    svam__free(ctx, t1);
    svam__free(ctx, t2);
    factor_free(ctx, &f);
    return st;
}
