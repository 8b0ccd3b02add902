/* em/coupler.c — the paper's directional coupler simulated by the 2D FDFD solver: grid
 * with faces on every interface, one-way launch of the first guide's field, coupling
 * length from the Poynting flux of each guide along the guides.
 * Based on: Fig. 2 of the seed paper (slab coupler, homogeneous and NUM claddings);
 * total-field/scattered-field sources (Taflove & Hagness ch. 5, here in the frequency
 * domain: b = A Q h − Q A h); coupled-mode power exchange between two supermodes. */
#include "em/internal.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define EM_PI 3.14159265358979323846
#define PML_LENGTH 0.3     /* absorber thickness (λ0) on every side */
#define SF_LENGTH 0.2      /* scattered-field region below the source (λ0) */

void svam_em_coupler_options_init(svam_em_coupler_options *o)
{
    memset(o, 0, sizeof *o);
    o->struct_size = sizeof *o;
    o->dx = 0.0075;
    o->dy = 0.0125;
    o->margin = 0.3;
    o->max_length = 200;
    o->want_field = 0;
}

void svam_em_coupler_result_free(svam_ctx *ctx, svam_em_coupler_result *r)
{
    if (!r)
        return;
    svam__free(ctx, r->x_edges);
    svam__free(ctx, r->y_edges);
    svam__free(ctx, r->field_abs);
    memset(r, 0, sizeof *r);
}

/* Permittivity (εxx, εyy) at abscissa x of the coupler. */
static void coupler_eps(const svam_em_coupler *c, double x, double e[2])
{
    double a = fabs(x), face_in = c->gap / 2, face_out = c->gap / 2 + c->core_width, d;
    if (a > face_in && a < face_out) {
        e[0] = e[1] = c->core_eps;
        return;
    }
    if (c->cladding == SVAM_EM_UNIFORM) {
        e[0] = c->eps_x;
        e[1] = c->eps_y;
        return;
    }
    /* stripes counted from the nearest core face: eps1 first */
    d = a <= face_in ? face_in - a : a - face_out;
    d = fmod(d, c->period);
    e[0] = e[1] = d < c->fill * c->period ? c->eps1 : c->eps2;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Cell edges across the guides: a face on the centre, every core face and stripe
 * interface; intervals split evenly into cells of at most dx. */
static svam_status build_x(svam_ctx *ctx, const svam_em_coupler *c, double dx, double margin,
                           double **edges, size_t *nx, size_t *npml)
{
    double face_out = c->gap / 2 + c->core_width, x_in = face_out + margin;
    double x_end = x_in + PML_LENGTH, *b = NULL, *e = NULL;
    size_t nb = 0, cap, k, m, n = 0, half;
    cap = 8;
    if (c->cladding == SVAM_EM_LAYERS)
        cap += 2 * svam__em_gap_stripes(c, NULL, NULL) +
               2 * (size_t)((x_end - face_out) / c->period) + 8;
    b = (double *)svam__malloc_array(ctx, cap, sizeof *b);
    if (!b)
        return svam__nomem(ctx, "em: coupler grid");
    b[nb++] = 0;
    b[nb++] = c->gap / 2;
    b[nb++] = face_out;
    b[nb++] = x_in;
    b[nb++] = x_end;
    if (c->cladding == SVAM_EM_LAYERS) {
        double pos = c->gap / 2, t[2];
        size_t ns = svam__em_gap_stripes(c, NULL, NULL);
        t[0] = c->fill * c->period;
        t[1] = (1 - c->fill) * c->period;
        for (k = 0; k + 1 < ns; k++) {
            pos -= t[k % 2];
            b[nb++] = pos;
        }
        for (pos = face_out, k = 0; nb < cap; k++) {
            pos += t[k % 2];
            if (pos >= x_end)
                break;
            b[nb++] = pos;
        }
    }
    qsort(b, nb, sizeof *b, cmp_double);
    for (k = 1, m = 1; k < nb; k++) /* drop slivers from rounding */
        if (b[k] - b[m - 1] > 1e-9)
            b[m++] = b[k];
    nb = m;
    b[nb - 1] = x_end;
    for (k = 0; k + 1 < nb; k++)
        n += (size_t)ceil((b[k + 1] - b[k]) / dx - 1e-9);
    half = n;
    if (2 * half > 4096) {
        svam__free(ctx, b);
        return svam__fail(ctx, SVAM_E_LIMIT, "em: coupler: %lu cells across (more than "
                          "4096): use a larger dx", (unsigned long)(2 * half));
    }
    e = (double *)svam__malloc_array(ctx, 2 * half + 1, sizeof *e);
    if (!e) {
        svam__free(ctx, b);
        return svam__nomem(ctx, "em: coupler grid");
    }
    e[half] = 0;
    for (k = 0, n = 0; k + 1 < nb; k++) {
        size_t cells = (size_t)ceil((b[k + 1] - b[k]) / dx - 1e-9), q;
        for (q = 1; q <= cells; q++) {
            double x = q == cells ? b[k + 1] : b[k] + (b[k + 1] - b[k]) * (double)q / (double)cells;
            e[half + n + q] = x;
            e[half - n - q] = -x;
        }
        n += cells;
    }
    *npml = 0;
    for (k = half; k < 2 * half; k++)
        if (0.5 * (e[k] + e[k + 1]) > x_in)
            (*npml)++;
    svam__free(ctx, b);
    *edges = e;
    *nx = 2 * half;
    return SVAM_OK;
}

/* Poynting flux along +y through the face above row j, split by halves x < 0, x > 0
 * (absorbing columns left out). ωε0 = 1. */
static void face_flux(const svam_em_grid *g, const em_cplx *h0, const em_cplx *h1, double dy,
                      double p[2])
{
    size_t i;
    p[0] = p[1] = 0;
    for (i = g->pml_cells[0]; i < g->nx - g->pml_cells[1]; i++) {
        const double *e = g->eps + 3 * i;
        double tyy = e[1] / (e[0] * e[1] - e[2] * e[2]);
        double hx = g->x_edges[i + 1] - g->x_edges[i];
        em_cplx dh = (h1[i] - h0[i]) / dy, hm = 0.5 * (h0[i] + h1[i]);
        double s = 0.5 * creal(I * tyy * dh * conj(hm)) * hx;
        p[g->x_edges[i] < 0 ? 0 : 1] += s;
    }
}

typedef struct launch {
    em_cplx *phi[2];      /* even, odd: #nx each */
    em_cplx beta[2];      /* propagation constants of the 2D scheme */
    double amp[2];
} launch;

/* Even and odd supermodes of the cross-section, equal power, adding in the first guide. */
static svam_status supermodes(svam_ctx *ctx, const svam_em_coupler *c, const svam_em_grid *g,
                              double dy, launch *L)
{
    double ne, no, k0 = 2 * EM_PI;
    em_row row;
    size_t i, i1 = 0, m;
    svam_status st;
    double x1 = -(c->gap / 2 + c->core_width / 2), best = 1e300;
    if ((st = svam_em_coupler_exact(ctx, c, NULL, &ne, &no)) != SVAM_OK)
        return st;
    if ((st = svam__em_row_init(ctx, g, 0, &row)) != SVAM_OK)
        return st;
    for (i = 0; i < g->nx; i++) {
        double xc = 0.5 * (g->x_edges[i] + g->x_edges[i + 1]);
        if (fabs(xc - x1) < best) {
            best = fabs(xc - x1);
            i1 = i;
        }
    }
    for (m = 0; m < 2 && st == SVAM_OK; m++) {
        double n = m ? no : ne, p[2];
        em_cplx b2, bc, *f = L->phi[m], z, ph, *h1;
        st = svam__em_row_mode(ctx, &row, k0 * k0 * n * n, f, &b2);
        if (st != SVAM_OK)
            break;
        bc = csqrt(b2);
        L->beta[m] = 2 / dy * casin(dy * bc / 2);
        ph = f[i1] / cabs(f[i1]);
        for (i = 0; i < g->nx; i++)
            f[i] /= ph;
        /* power of the mode alone through one face, for equal launch powers */
        h1 = (em_cplx *)svam__malloc_array(ctx, g->nx, sizeof *h1);
        if (!h1) {
            st = svam__nomem(ctx, "em: coupler modes");
            break;
        }
        z = cexp(-I * L->beta[m] * dy);
        for (i = 0; i < g->nx; i++)
            h1[i] = f[i] * z;
        face_flux(g, f, h1, dy, p);
        svam__free(ctx, h1);
        if (!(p[0] + p[1] > 0)) {
            st = svam__fail(ctx, SVAM_E_NOT_CONVERGED, "em: coupler: supermode %d carries "
                            "no power", (int)m);
            break;
        }
        L->amp[m] = 1 / sqrt(p[0] + p[1]);
    }
    svam__em_row_free(ctx, &row);
    return st;
}

/* First maximum of the transferred share t over faces (≥ half the largest), parabolic
 * between faces; *pos in face indices. 0 if none. */
static int first_peak(const double *t, size_t n, double *pos, double *value)
{
    double tmax = 0;
    size_t k;
    for (k = 0; k < n; k++)
        if (t[k] > tmax)
            tmax = t[k];
    if (!(tmax > 0.01))
        return 0;
    for (k = 1; k + 1 < n; k++) {
        if (t[k] >= 0.5 * tmax && t[k] >= t[k - 1] && t[k] > t[k + 1]) {
            double den = t[k - 1] - 2 * t[k] + t[k + 1];
            double d = den < 0 ? 0.5 * (t[k - 1] - t[k + 1]) / den : 0;
            *pos = (double)k + d;
            *value = t[k] - 0.25 * (t[k - 1] - t[k + 1]) * d;
            return 1;
        }
    }
    return 0;
}

svam_status svam_em_coupler_run(svam_ctx *ctx, const svam_em_coupler *c,
                                const svam_em_coupler_options *opt,
                                svam_em_coupler_result *out)
{
    svam_em_coupler_options o;
    svam_em_grid g;
    em_system sys;
    launch L;
    double *xe = NULL, *ye = NULL, *eps = NULL, *t = NULL, len_pred, len;
    em_cplx *b = NULL, *h = NULL, *hin = NULL, *tmp = NULL;
    size_t nx = 0, npx = 0, npy, nsf, ntf, ny, js, i, j, m, nf;
    svam_status st;
    if (out)
        memset(out, 0, sizeof *out);
    if (!ctx || !out)
        return ctx ? svam__fail(ctx, SVAM_E_INVALID_ARG, "em: coupler: out is NULL")
                   : SVAM_E_INVALID_ARG;
    svam_em_coupler_options_init(&o);
    if (opt) {
        if (opt->struct_size != sizeof *opt)
            return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: coupler options not initialised");
        o = *opt;
    }
    if (!(o.dx > 0 && o.dy > 0 && o.margin > 0 && o.max_length > 0) || !isfinite(o.dx) ||
        !isfinite(o.dy) || !isfinite(o.margin) || !isfinite(o.max_length))
        return svam__fail(ctx, SVAM_E_INVALID_ARG, "em: coupler: dx, dy, margin and "
                          "max_length must be positive");
    if ((st = svam__em_check_coupler(ctx, c)) != SVAM_OK)
        return st;
    {
        /* Cladding beyond the cores: at least 3 decay lengths of the odd supermode's tail
         * (the absorber must not touch it), measured in the outer medium's stretched
         * metric (layers: their homogenized ε_e, ε_o). */
        double ne, no, ex = c->eps_x, ey = c->eps_y, q;
        if ((st = svam_em_coupler_exact(ctx, c, NULL, &ne, &no)) != SVAM_OK)
            return st;
        if (c->cladding == SVAM_EM_LAYERS) {
            ex = 1 / (c->fill / c->eps1 + (1 - c->fill) / c->eps2);
            ey = c->fill * c->eps1 + (1 - c->fill) * c->eps2;
        }
        q = ey / ex * (no * no - ex);
        if (q > 0 && 3 / (2 * EM_PI * sqrt(q)) > o.margin)
            o.margin = 3 / (2 * EM_PI * sqrt(q));
    }
    if ((st = build_x(ctx, c, o.dx, o.margin, &xe, &nx, &npx)) != SVAM_OK)
        return st;
    memset(&L, 0, sizeof L);
    memset(&sys, 0, sizeof sys);
    memset(&g, 0, sizeof g);
    L.phi[0] = (em_cplx *)svam__malloc_array(ctx, 2 * nx, sizeof *L.phi[0]);
    eps = (double *)svam__malloc_array(ctx, 3 * nx, sizeof *eps);
    if (!L.phi[0] || !eps) {
        st = svam__nomem(ctx, "em: coupler");
        goto done;
    }
    L.phi[1] = L.phi[0] + nx;
    for (i = 0; i < nx; i++) {
        double e2[2];
        coupler_eps(c, 0.5 * (xe[i] + xe[i + 1]), e2);
        eps[3 * i] = e2[0];
        eps[3 * i + 1] = e2[1];
        eps[3 * i + 2] = 0;
    }
    /* The cross-section alone (one row) gives the launch and the guide's length. */
    g.nx = nx;
    g.ny = 1;
    g.x_edges = xe;
    g.y_edges = xe;
    g.eps = eps;
    g.pml_cells[0] = g.pml_cells[1] = npx;
    g.wavelength = 1;
    if ((st = supermodes(ctx, c, &g, o.dy, &L)) != SVAM_OK)
        goto done;
    out->n_even = creal(L.beta[0]) / (2 * EM_PI);
    out->n_odd = creal(L.beta[1]) / (2 * EM_PI);
    len_pred = creal(L.beta[0] - L.beta[1]) > 0 ? EM_PI / creal(L.beta[0] - L.beta[1]) : INFINITY;
    len = 1.25 * len_pred + 0.3;
    if (!(len <= o.max_length))
        len = o.max_length;
    npy = (size_t)ceil(PML_LENGTH / o.dy - 1e-9);
    nsf = (size_t)ceil(SF_LENGTH / o.dy - 1e-9);
    ntf = (size_t)ceil(len / o.dy - 1e-9);
    ny = npy + nsf + ntf + npy;
    js = npy + nsf;
    if (ny > ((size_t)1 << 31) / nx) {
        st = svam__fail(ctx, SVAM_E_LIMIT, "em: coupler: %lu x %lu cells: use larger steps",
                        (unsigned long)nx, (unsigned long)ny);
        goto done;
    }
    ye = (double *)svam__malloc_array(ctx, ny + 1, sizeof *ye);
    {
        double *eall = (double *)svam__malloc_array(ctx, 3 * nx * ny, sizeof *eall);
        if (!ye || !eall) {
            svam__free(ctx, eall);
            st = svam__nomem(ctx, "em: coupler grid");
            goto done;
        }
        for (j = 0; j < ny; j++)
            memcpy(eall + 3 * nx * j, eps, 3 * nx * sizeof *eps);
        svam__free(ctx, eps);
        eps = eall;
    }
    for (j = 0; j <= ny; j++) /* y = 0 at the source */
        ye[j] = ((double)j - (double)js) * o.dy;
    g.ny = ny;
    g.y_edges = ye;
    g.eps = eps;
    g.pml_cells[2] = g.pml_cells[3] = npy;
    if ((st = svam__em_assemble(ctx, &g, &sys)) != SVAM_OK)
        goto done;
    b = (em_cplx *)svam__calloc(ctx, nx * ny, sizeof *b);
    h = (em_cplx *)svam__malloc_array(ctx, nx * ny, sizeof *h);
    hin = (em_cplx *)svam__malloc_array(ctx, 2 * nx, sizeof *hin);
    tmp = (em_cplx *)svam__malloc_array(ctx, nx, sizeof *tmp);
    nf = ny - npy - js - 1;
    t = (double *)svam__malloc_array(ctx, nf, sizeof *t);
    if (!b || !h || !hin || !tmp || !t) {
        st = svam__nomem(ctx, "em: coupler fields");
        goto done;
    }
    /* Incident field on rows js−1 and js (centres at −dy/2, +dy/2), then the TF/SF
     * sources b_{js−1} = L_jsᵀ h_js, b_js = −L_js h_{js−1}. */
    for (i = 0; i < nx; i++) {
        hin[i] = hin[nx + i] = 0;
        for (m = 0; m < 2; m++) {
            hin[i] += L.amp[m] * L.phi[m][i] * cexp(I * L.beta[m] * o.dy / 2);
            hin[nx + i] += L.amp[m] * L.phi[m][i] * cexp(-I * L.beta[m] * o.dy / 2);
        }
    }
    svam__em_coupling_apply(&sys, js, 1, hin + nx, b + (js - 1) * nx);
    svam__em_coupling_apply(&sys, js, 0, hin, tmp);
    for (i = 0; i < nx; i++)
        b[js * nx + i] = -tmp[i];
    if ((st = svam__em_solve_system(ctx, &sys, b, h, &out->stats)) != SVAM_OK)
        goto done;
    /* The second guide's share of the power, face by face from the source. */
    for (j = 0; j < nf; j++) {
        double p[2];
        face_flux(&g, h + (js + j) * nx, h + (js + j + 1) * nx, o.dy, p);
        t[j] = p[0] + p[1] > 0 ? p[1] / (p[0] + p[1]) : 0;
    }
    {
        double pos, val;
        if (first_peak(t, nf, &pos, &val)) {
            /* face j (rows js+j, js+j+1) lies at y = (j + 1) dy; the source at y = 0 */
            out->coupling_length = (pos + 1) * o.dy;
            out->max_transfer = val;
        } else {
            out->coupling_length = INFINITY;
            for (j = 0; j < nf; j++)
                if (t[j] > out->max_transfer)
                    out->max_transfer = t[j];
        }
    }
    out->nx = nx;
    out->ny = ny;
    if (o.want_field) {
        out->field_abs = (double *)svam__malloc_array(ctx, nx * ny, sizeof *out->field_abs);
        if (!out->field_abs) {
            st = svam__nomem(ctx, "em: coupler field");
            goto done;
        }
        for (i = 0; i < nx * ny; i++)
            out->field_abs[i] = cabs(h[i]);
        out->x_edges = xe;
        out->y_edges = ye;
        xe = ye = NULL;
    }
done:
    if (st != SVAM_OK) {
        svam__free(ctx, out->field_abs);
        memset(out, 0, sizeof *out);
    }
    svam__em_system_free(ctx, &sys);
    svam__free(ctx, xe);
    svam__free(ctx, ye);
    svam__free(ctx, eps);
    svam__free(ctx, L.phi[0]);
    svam__free(ctx, b);
    svam__free(ctx, h);
    svam__free(ctx, hin);
    svam__free(ctx, tmp);
    svam__free(ctx, t);
    return st;
}
