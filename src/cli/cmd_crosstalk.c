/* cli/cmd_crosstalk.c — `svam crosstalk OUTDIR --plane z=V --frequency HZ --from K --to L`:
 * the 2D FDFD solver on a plane section of a generated SVAM: ε1 and ε2 in their real
 * shapes, the components as PEC (or --component-eps), a line source on component K's
 * outline, the coupling to component L; the same with the layers replaced by air, ε_o
 * and ε2. Prints dB, writes an |H| picture.
 * Based on: svam/render.h (exact plane sections), svam/em.h (FDFD); ports as rings of
 * cells around each component, the two-port's maximum power efficiency from its
 * impedance matrix (as in wireless power transfer), reciprocal. */
#define _XOPEN_SOURCE 700
#include "svam/em.h"
#include "svam/io.h"
#include "svam/mesh.h"
#include "svam/render.h"
#include <complex.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int svam_cli_crosstalk(int argc, char **argv);
int svam__cli_read_outdir(svam_ctx *ctx, const char *dir, int with_components, svam_mesh *meshes,
                          size_t cap, size_t *n, size_t *n_components, int *has_outline);

#define MAX_MESHES 260
#define MAX_CELLS 160        /* per axis: the direct solver costs n³ per row */
#define CELLS_PER_WAVELENGTH 20.0
#define PML_CELLS 12
#define SPEED_OF_LIGHT_MM_PER_S 299792458e3

static void crosstalk_usage(FILE *f)
{
    fprintf(f,
            "usage: svam crosstalk OUTDIR --plane AXIS=VALUE --frequency HZ --from K --to L\n"
            "                      [--component-eps E] [-o PICTURE.png]\n"
            "Solve the 2D full-wave problem (H out of the plane) on a plane section of a\n"
            "generated SVAM: material_1 (eps1) and material_2 (eps2) of OUTDIR/report.json in\n"
            "their real shapes, the components OUTDIR/inputs/component_<k+1>.stl (k: the\n"
            "component's index in the report, from 0) as perfect conductors (or permittivity\n"
            "E), air elsewhere, absorbing layers all round. A line source on component K's\n"
            "outline (the ring of cells around it) drives the section; Z_LK is the field\n"
            "summed over L's ring. Printed: the largest share of K's power a load on L can\n"
            "take (the two-port's maximum efficiency, dB; reciprocal: K->L = L->K) and\n"
            "|Z_LK - Z_KL| / |Z_LK|. The same with the layers replaced by air, by eps_o and by\n"
            "eps2, for comparison. Lengths in mm.\n"
            "  -o PICTURE  |H| of the layered section, source K (default\n"
            "              OUTDIR/crosstalk_K_L.png)\n"
            "Exit status: 0 done, 1 a solve failed, 2 bad usage or unreadable input.\n");
}

/* A number after "key": in a JSON text (the report is svam's own, flat enough). */
static int json_number(const char *text, const char *key, double *out)
{
    char pat[64];
    const char *p;
    char *end;
    snprintf(pat, sizeof pat, "\"%s\":", key);
    p = strstr(text, pat);
    if (!p)
        return 0;
    *out = strtod(p + strlen(pat), &end);
    return end != p + strlen(pat) && isfinite(*out);
}

static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    long n;
    char *s;
    if (!f)
        return NULL;
    if (fseek(f, 0, SEEK_END) || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET)) {
        fclose(f);
        return NULL;
    }
    s = (char *)malloc((size_t)n + 1);
    if (s && fread(s, 1, (size_t)n, f) != (size_t)n) {
        free(s);
        s = NULL;
    }
    if (s)
        s[n] = 0;
    fclose(f);
    return s;
}

typedef struct raster {
    size_t nx, ny;
    double u0, v0, h;
} raster;

static int cmp_cross(const void *a, const void *b)
{
    double x = ((const double *)a)[0], y = ((const double *)b)[0];
    return x < y ? -1 : x > y;
}

/* mask[c] = 1 where the cell centre is inside the polygons (nonzero winding). */
static int rasterize(const svam_polygons *p, const raster *r, uint8_t *mask)
{
    double *cross = (double *)malloc((p->np + 1) * 2 * sizeof(double));
    size_t j, i, k, l;
    if (!cross)
        return 0;
    for (j = 0; j < r->ny; j++) {
        double v = r->v0 + (j + 0.5) * r->h;
        size_t nc = 0;
        for (l = 0; l < p->nloops; l++) {
            for (k = p->start[l]; k < p->start[l + 1]; k++) {
                size_t kn = k + 1 < p->start[l + 1] ? k + 1 : p->start[l];
                const double *a = p->P + 2 * k, *b = p->P + 2 * kn;
                if ((a[1] <= v) != (b[1] <= v)) {
                    cross[2 * nc] = a[0] + (v - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
                    cross[2 * nc + 1] = b[1] > a[1] ? 1 : -1;
                    nc++;
                }
            }
        }
        qsort(cross, nc, 2 * sizeof(double), cmp_cross);
        {
            int wind = 0; /* of the crossings left of the cell centre */
            for (i = 0, k = 0; i < r->nx; i++) {
                double u = r->u0 + (i + 0.5) * r->h;
                for (; k < nc && cross[2 * k] < u; k++)
                    wind += (int)cross[2 * k + 1];
                if (wind != 0)
                    mask[j * r->nx + i] = 1;
            }
        }
    }
    free(cross);
    return 1;
}

/* Cells outside component k's cells and 4-adjacent to one: its port ring. */
static size_t ring(const raster *r, const uint8_t *comp, uint8_t id, uint8_t *out)
{
    size_t i, j, n = 0;
    for (j = 0; j < r->ny; j++)
        for (i = 0; i < r->nx; i++) {
            size_t c = j * r->nx + i;
            out[c] = 0;
            if (comp[c] == id)
                continue;
            if ((i > 0 && comp[c - 1] == id) || (i + 1 < r->nx && comp[c + 1] == id) ||
                (j > 0 && comp[c - r->nx] == id) || (j + 1 < r->ny && comp[c + r->nx] == id)) {
                out[c] = 1;
                n++;
            }
        }
    return n;
}

static double complex ring_sum(const double *field, const uint8_t *ringm, size_t n)
{
    double complex s = 0;
    size_t c;
    for (c = 0; c < n; c++)
        if (ringm[c])
            s += field[2 * c] + I * field[2 * c + 1];
    return s;
}

/* The largest fraction of the power a source on port K delivers that a passive load on
 * port L can take (the two-port's maximum efficiency): with R = −Im Z (exp(+iωt): the
 * power-carrying part, J0/4 for a point source), χ = |Z_LK|² / (R_KK R_LL − R_LK²),
 * η = χ / (1 + √(1 + χ))² ≤ 1. z: Z_KK, Z_LK, Z_KL, Z_LL. */
static double best_transfer(const double complex z[4])
{
    double complex m = 0.5 * (z[1] + z[2]);
    double r11 = -cimag(z[0]), r22 = -cimag(z[3]), r21 = -cimag(m);
    double den = r11 * r22 - r21 * r21, chi, t;
    if (!(den > 0))
        return NAN;
    chi = creal(m * conj(m)) / den;
    t = 1 + sqrt(1 + chi);
    return chi / (t * t);
}

static void heat(double t, uint8_t *rgb)
{
    double s = t < 0 ? 0 : t > 1 ? 1 : t;
    rgb[0] = (uint8_t)(255 * (s < 0.5 ? 0 : 2 * s - 1) + 0.5);
    rgb[1] = (uint8_t)(255 * (s < 0.5 ? 2 * s : 1.5 - s) + 0.5);
    rgb[2] = (uint8_t)(255 * (s < 0.5 ? 1 - s : 0.5 * (1 - s)) + 0.5);
}

/* |H| on a log scale (60 dB), PEC cells grey, material-1 cells darkened slightly. */
static int picture(svam_ctx *ctx, const char *path, const raster *r, const double *field,
                   const uint8_t *comp, const uint8_t *mat)
{
    size_t scale = 600 / r->nx ? 600 / r->nx : 1, w = r->nx * scale, h = r->ny * scale, x, y;
    uint8_t *rgb = (uint8_t *)malloc(w * h * 3);
    double vmax = 0;
    size_t c;
    int st;
    if (!rgb)
        return 1;
    for (c = 0; c < r->nx * r->ny; c++) {
        size_t i = c % r->nx, j = c / r->nx;
        if (i >= PML_CELLS && i + PML_CELLS < r->nx && j >= PML_CELLS && j + PML_CELLS < r->ny &&
            !comp[c] && hypot(field[2 * c], field[2 * c + 1]) > vmax)
            vmax = hypot(field[2 * c], field[2 * c + 1]);
    }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t i = x / scale, j = r->ny - 1 - y / scale;
            uint8_t *p = rgb + 3 * (y * w + x);
            c = j * r->nx + i;
            if (comp[c]) {
                p[0] = p[1] = p[2] = 160;
            } else {
                double a = hypot(field[2 * c], field[2 * c + 1]);
                heat(vmax > 0 && a > 0 ? 1 + log10(a / vmax) / 3 : 0, p);
                if (mat[c] == 1) {
                    p[0] = (uint8_t)(p[0] * 0.8);
                    p[1] = (uint8_t)(p[1] * 0.8);
                    p[2] = (uint8_t)(p[2] * 0.8);
                }
            }
        }
    st = svam_io_write_png(ctx, path, (uint32_t)w, (uint32_t)h, rgb);
    free(rgb);
    return st != SVAM_OK;
}

typedef struct scene {
    raster r;
    uint8_t *mat;   /* 0 air, 1 material 1, 2 material 2 */
    uint8_t *comp;  /* 0 none, k+1 component k */
    double wavelength;
} scene;

/* Solve with the layers as given (fill 0) or replaced by permittivity fill; Z_ab. */
static int solve_pair(svam_ctx *ctx, const scene *s, double eps1, double eps2, double fill,
                      double comp_eps, const uint8_t *ring_k, const uint8_t *ring_l,
                      double complex z[4], double *field_k)
{
    size_t n = s->r.nx * s->r.ny, c, i;
    double *xe = (double *)malloc((s->r.nx + 1) * sizeof(double));
    double *ye = (double *)malloc((s->r.ny + 1) * sizeof(double));
    double *eps = (double *)malloc(3 * n * sizeof(double));
    double *src = (double *)malloc(2 * n * sizeof(double));
    double *f = (double *)malloc(2 * n * sizeof(double));
    uint8_t *pec = (uint8_t *)malloc(n);
    svam_em_grid g;
    int k, ok = 1;
    if (!xe || !ye || !eps || !src || !f || !pec) {
        ok = 0;
        goto done;
    }
    for (i = 0; i <= s->r.nx; i++)
        xe[i] = s->r.u0 + i * s->r.h;
    for (i = 0; i <= s->r.ny; i++)
        ye[i] = s->r.v0 + i * s->r.h;
    for (c = 0; c < n; c++) {
        double e = s->mat[c] == 0 ? 1 : fill > 0 ? fill : s->mat[c] == 1 ? eps1 : eps2;
        pec[c] = s->comp[c] && comp_eps <= 0;
        if (s->comp[c] && comp_eps > 0)
            e = comp_eps;
        eps[3 * c] = eps[3 * c + 1] = e;
        eps[3 * c + 2] = 0;
    }
    memset(&g, 0, sizeof g);
    g.nx = s->r.nx;
    g.ny = s->r.ny;
    g.x_edges = xe;
    g.y_edges = ye;
    g.eps = eps;
    g.pec = pec;
    g.pml_cells[0] = g.pml_cells[1] = g.pml_cells[2] = g.pml_cells[3] = PML_CELLS;
    g.wavelength = s->wavelength;
    for (k = 0; k < 2 && ok; k++) {
        const uint8_t *from = k ? ring_l : ring_k;
        for (c = 0; c < n; c++) {
            src[2 * c] = from[c] ? 1 : 0;
            src[2 * c + 1] = 0;
        }
        if (svam_em_solve(ctx, &g, src, f, NULL) != SVAM_OK) {
            ok = 0;
            break;
        }
        z[2 * k] = ring_sum(f, ring_k, n);     /* Z_K,from */
        z[2 * k + 1] = ring_sum(f, ring_l, n); /* Z_L,from */
        if (k == 0 && field_k)
            memcpy(field_k, f, 2 * n * sizeof(double));
    }
done:
    free(xe);
    free(ye);
    free(eps);
    free(src);
    free(f);
    free(pec);
    return ok;
}

static int parse_index(const char *s, long *out)
{
    char *end;
    long v;
    if (!s)
        return 0;
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < 0)
        return 0;
    *out = v;
    return 1;
}

int svam_cli_crosstalk(int argc, char **argv)
{
    const char *outdir = NULL, *plane = NULL, *pic = NULL;
    double freq = 0, comp_eps = 0, eps1, eps2, eps_o, value = 0, lo[2], hi[2];
    long from = -1, to = -1;
    int a, axis = 2, rc = 0;
    svam_ctx ctx;
    svam_mesh meshes[MAX_MESHES];
    svam_polygons polys[MAX_MESHES];
    size_t nm = 0, ncomp = 0, k, n = 0, np = 0;
    int has_outline = 0;
    char path[4096], *report;
    scene s;
    uint8_t *ring_k = NULL, *ring_l = NULL;
    double *field = NULL;
    memset(&s, 0, sizeof s);
    memset(polys, 0, sizeof polys);
    for (a = 1; a < argc; a++) {
        const char *o = argv[a], *v = a + 1 < argc ? argv[a + 1] : NULL;
        char *end;
        if (!strcmp(o, "--help") || !strcmp(o, "-h")) {
            crosstalk_usage(stdout);
            return 0;
        } else if (o[0] != '-' && !outdir) {
            outdir = o;
            continue;
        } else if (!v) {
            fprintf(stderr, "svam crosstalk: %s needs a value (try --help)\n", o);
            return 2;
        } else if (!strcmp(o, "--plane")) {
            plane = v;
        } else if (!strcmp(o, "--frequency")) {
            freq = strtod(v, &end);
            if (*end || !(freq > 0) || !isfinite(freq)) {
                fprintf(stderr, "svam crosstalk: --frequency '%s' is not a positive number\n", v);
                return 2;
            }
        } else if (!strcmp(o, "--component-eps")) {
            comp_eps = strtod(v, &end);
            if (*end || !(comp_eps > 0) || !isfinite(comp_eps)) {
                fprintf(stderr, "svam crosstalk: --component-eps '%s' is not positive\n", v);
                return 2;
            }
        } else if (!strcmp(o, "--from")) {
            if (!parse_index(v, &from)) {
                fprintf(stderr, "svam crosstalk: --from '%s' is not a component index\n", v);
                return 2;
            }
        } else if (!strcmp(o, "--to")) {
            if (!parse_index(v, &to)) {
                fprintf(stderr, "svam crosstalk: --to '%s' is not a component index\n", v);
                return 2;
            }
        } else if (!strcmp(o, "-o")) {
            pic = v;
        } else {
            fprintf(stderr, "svam crosstalk: unknown option '%s' (try --help)\n", o);
            return 2;
        }
        a++;
    }
    if (!outdir || !plane || freq <= 0 || from < 0 || to < 0 || from == to) {
        fprintf(stderr, "svam crosstalk: needs OUTDIR, --plane, --frequency and two different "
                        "components --from and --to (try --help)\n");
        return 2;
    }
    {
        char *end;
        if (!plane[0] || plane[1] != '=' || !strchr("xyz", plane[0]) ||
            (value = strtod(plane + 2, &end), *end) || !isfinite(value)) {
            fprintf(stderr, "svam crosstalk: --plane '%s' is not AXIS=VALUE\n", plane);
            return 2;
        }
        axis = plane[0] - 'x';
    }
    snprintf(path, sizeof path, "%s/report.json", outdir);
    report = read_text(path);
    if (!report || !json_number(report, "eps1", &eps1) || !json_number(report, "eps2", &eps2)) {
        fprintf(stderr, "svam crosstalk: %s: cannot read eps1/eps2\n", path);
        free(report);
        return 2;
    }
    if (!json_number(report, "eps_o", &eps_o))
        eps_o = 0.5 * (eps1 + eps2);
    free(report);
    svam_ctx_init(&ctx);
    if (svam__cli_read_outdir(&ctx, outdir, 1, meshes, MAX_MESHES, &nm, &ncomp, &has_outline)) {
        fprintf(stderr, "svam crosstalk: %s\n", ctx.message);
        return 2;
    }
    if (ncomp > 250) {
        fprintf(stderr, "svam crosstalk: %s has more than 250 components\n", outdir);
        rc = 2;
        goto done;
    }
    if ((size_t)from >= ncomp || (size_t)to >= ncomp) {
        fprintf(stderr, "svam crosstalk: %s has %lu components (indices 0..%lu)\n", outdir,
                (unsigned long)ncomp, (unsigned long)(ncomp ? ncomp - 1 : 0));
        rc = 2;
        goto done;
    }
    /* Sections; the view is the bounding box of all of them. */
    lo[0] = lo[1] = 1e300;
    hi[0] = hi[1] = -1e300;
    for (k = 0; k < nm; k++) {
        size_t q;
        if (svam_render_section(&ctx, &meshes[k], axis, value, &polys[k]) != SVAM_OK) {
            fprintf(stderr, "svam crosstalk: section of mesh %lu: %s\n", (unsigned long)k,
                    ctx.message);
            rc = 1;
            goto done;
        }
        np = k + 1;
        for (q = 0; q < polys[k].np; q++) {
            int d;
            for (d = 0; d < 2; d++) {
                if (polys[k].P[2 * q + d] < lo[d])
                    lo[d] = polys[k].P[2 * q + d];
                if (polys[k].P[2 * q + d] > hi[d])
                    hi[d] = polys[k].P[2 * q + d];
            }
        }
    }
    if (!(hi[0] > lo[0] && hi[1] > lo[1])) {
        fprintf(stderr, "svam crosstalk: the plane %s misses the design\n", plane);
        rc = 2;
        goto done;
    }
    {
        double emax = eps1 > eps2 ? eps1 : eps2, lmin, pad, span;
        if (comp_eps > emax)
            emax = comp_eps;
        s.wavelength = SPEED_OF_LIGHT_MM_PER_S / freq;
        lmin = s.wavelength / sqrt(emax);
        span = hi[0] - lo[0] > hi[1] - lo[1] ? hi[0] - lo[0] : hi[1] - lo[1];
        /* air around: a quarter wavelength, at most half the design */
        pad = 0.25 * s.wavelength < 0.5 * span ? 0.25 * s.wavelength : 0.5 * span;
        span += 2 * pad;
        /* the finer of 20 cells per wavelength and the finest grid affordable */
        s.r.h = lmin / CELLS_PER_WAVELENGTH;
        if (span / (MAX_CELLS - 2 * PML_CELLS) < s.r.h)
            s.r.h = span / (MAX_CELLS - 2 * PML_CELLS);
        if (span / s.r.h + 2 * PML_CELLS > MAX_CELLS)
            s.r.h = span / (MAX_CELLS - 2 * PML_CELLS);
        s.r.nx = (size_t)ceil((hi[0] - lo[0] + 2 * pad) / s.r.h) + 2 * PML_CELLS;
        s.r.ny = (size_t)ceil((hi[1] - lo[1] + 2 * pad) / s.r.h) + 2 * PML_CELLS;
        s.r.u0 = lo[0] - pad - PML_CELLS * s.r.h;
        s.r.v0 = lo[1] - pad - PML_CELLS * s.r.h;
        n = s.r.nx * s.r.ny;
        printf("section %s of %s: %lu x %lu cells of %.4g mm (%.1f per wavelength in the "
               "densest medium), wavelength %.4g mm\n", plane, outdir, (unsigned long)s.r.nx,
               (unsigned long)s.r.ny, s.r.h, lmin / s.r.h, s.wavelength);
    }
    s.mat = (uint8_t *)calloc(n, 1);
    s.comp = (uint8_t *)calloc(n, 1);
    ring_k = (uint8_t *)malloc(n);
    ring_l = (uint8_t *)malloc(n);
    field = (double *)malloc(2 * n * sizeof(double));
    if (!s.mat || !s.comp || !ring_k || !ring_l || !field) {
        fprintf(stderr, "svam crosstalk: out of memory\n");
        rc = 1;
        goto done;
    }
    for (k = 0; k < 2 + ncomp; k++) {
        uint8_t *m = (uint8_t *)calloc(n, 1);
        size_t c;
        if (!m || !rasterize(&polys[k], &s.r, m)) {
            free(m);
            fprintf(stderr, "svam crosstalk: out of memory\n");
            rc = 1;
            goto done;
        }
        for (c = 0; c < n; c++)
            if (m[c]) {
                if (k < 2)
                    s.mat[c] = (uint8_t)(k + 1);
                else
                    s.comp[c] = (uint8_t)(k - 1); /* component k-2 → id k-1 */
            }
        free(m);
    }
    if (!ring(&s.r, s.comp, (uint8_t)(from + 1), ring_k) ||
        !ring(&s.r, s.comp, (uint8_t)(to + 1), ring_l)) {
        fprintf(stderr, "svam crosstalk: component %ld or %ld does not meet the plane %s (or "
                "is smaller than a cell)\n", from, to, plane);
        rc = 2;
        goto done;
    }
    {
        const char *label[4] = {"layers", "air", "eps_o", "eps2"};
        double fills[4] = {0, 1, eps_o, eps2}, db[4];
        int q;
        printf("%-8s %10s %14s\n", "section", "K->L (dB)", "reciprocity");
        for (q = 0; q < 4; q++) {
            double complex z[4];
            double rec;
            if (!solve_pair(&ctx, &s, eps1, eps2, fills[q], comp_eps, ring_k, ring_l, z,
                            q == 0 ? field : NULL)) {
                fprintf(stderr, "svam crosstalk: %s: %s\n", label[q],
                        ctx.message[0] ? ctx.message : "out of memory");
                rc = 1;
                goto done;
            }
            /* z[1] = Z_LK (source K), z[2] = Z_KL (source L) */
            rec = cabs(z[1] - z[2]) / cabs(z[1]);
            db[q] = 10 * log10(best_transfer(z));
            printf("%-8s %10.2f %14.2e\n", label[q], db[q], rec);
        }
        printf("layers against air %+.2f dB, eps_o %+.2f dB, eps2 %+.2f dB\n", db[0] - db[1],
               db[0] - db[2], db[0] - db[3]);
    }
    if (!pic) {
        snprintf(path, sizeof path, "%s/crosstalk_%ld_%ld.png", outdir, from, to);
        pic = path;
    }
    if (picture(&ctx, pic, &s.r, field, s.comp, s.mat)) {
        fprintf(stderr, "svam crosstalk: cannot write %s: %s\n", pic, ctx.message);
        rc = 2;
    } else {
        printf("picture: %s\n", pic);
    }
done:
    for (k = 0; k < np; k++)
        svam_polygons_free(&ctx, &polys[k]);
    for (k = 0; k < nm; k++)
        svam_mesh_free(&ctx, &meshes[k]);
    free(s.mat);
    free(s.comp);
    free(ring_k);
    free(ring_l);
    free(field);
    return rc;
}
