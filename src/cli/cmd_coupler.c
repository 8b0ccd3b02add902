/* cli/cmd_coupler.c — `svam coupler`: the paper's Fig. 2 in one command. Two slab guides
 * with air, ε2, ε_e, ε_o, the homogenized NUM and the actual layers between them,
 * simulated by the 2D FDFD solver; coupling lengths as a table or JSON, |H| pictures.
 * Based on: svam/em.h (FDFD, exact slab supermodes); the seed paper's Fig. 2. */
#define _XOPEN_SOURCE 700
#include "svam/em.h"
#include "svam/io.h"
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

int svam_cli_coupler(int argc, char **argv);

#define N_CASES 6
#define PIXELS_PER_WAVELENGTH 60.0

static void coupler_usage(FILE *f)
{
    fprintf(f,
            "usage: svam coupler [--core-eps 10] [--core-width 0.15] [--gap 0.3] [--eps1 10]\n"
            "                    [--eps2 2.5] [--fill 0.5] [--period 0.05] [--dx 0.0075]\n"
            "                    [--dy 0.0125] [--json] [-o DIR]\n"
            "Simulate the directional coupler of the paper's Fig. 2 with the 2D FDFD solver\n"
            "(H out of the plane): two slab guides (core permittivity, width, gap in\n"
            "free-space wavelengths) with six claddings: air, eps2, eps_e and eps_o (series\n"
            "and parallel mixtures of eps1 and eps2 at fill), the homogenized NUM (eps_x =\n"
            "eps_e across the gap, eps_y = eps_o along the guides) and the actual layers\n"
            "(eps1 stripes fill*period thick touching each core, then eps2, outwards on both\n"
            "sides). Power is launched in one guide; the coupling length is where the other\n"
            "guide's power first peaks.\n"
            "  --json      print {\"wavelength\":1,\"cases\":[{\"name\":...,\"eps_x\":...,\n"
            "              \"eps_y\":...,\"coupling_length\":...,\"max_transfer\":...},...]}\n"
            "              (\"inf\": no transfer)\n"
            "  -o DIR      also write DIR/coupler_<case>.png: |H|, guides vertical, source\n"
            "              at the bottom, core faces as white lines\n"
            "  --dx, --dy  grid steps across and along the guides (wavelengths)\n"
            "Exit status: 0 done, 1 a simulation failed, 2 bad usage or a file cannot be\n"
            "written.\n");
}

static int parse_num(const char *opt, const char *s, double *out)
{
    char *end;
    double v;
    if (!s) {
        fprintf(stderr, "svam coupler: %s needs a value\n", opt);
        return 0;
    }
    errno = 0;
    v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v) || !(v > 0)) {
        fprintf(stderr, "svam coupler: %s: '%s' is not a positive number\n", opt, s);
        return 0;
    }
    *out = v;
    return 1;
}

/* black → blue → cyan → yellow → white */
static void colour(double t, unsigned char *rgb)
{
    static const double stops[5][3] = {
        {0, 0, 0}, {0.1, 0.2, 0.8}, {0.0, 0.8, 0.9}, {1.0, 0.9, 0.1}, {1, 1, 1}};
    double s = (t < 0 ? 0 : t > 1 ? 1 : t) * 4;
    int k = s >= 4 ? 3 : (int)s, c;
    double u = s - k;
    for (c = 0; c < 3; c++)
        rgb[c] = (unsigned char)(255 * ((1 - u) * stops[k][c] + u * stops[k + 1][c]) + 0.5);
}

static size_t find_cell(const double *e, size_t n, double v)
{
    size_t lo = 0, hi = n;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (e[mid] <= v)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/* |H| over the simulated guide (absorbers and the region below the source left out). */
static int write_picture(svam_ctx *ctx, const char *path, const svam_em_coupler *c,
                         const svam_em_coupler_result *r)
{
    double x0 = -(c->gap / 2 + c->core_width + 0.3), x1 = -x0, y0 = 0;
    double y1 = r->y_edges[r->ny] - 0.3, vmax = 0;
    uint32_t w = (uint32_t)((x1 - x0) * PIXELS_PER_WAVELENGTH), h, px, py;
    unsigned char *rgb;
    size_t i, j;
    int st;
    if (y1 <= y0)
        return 0;
    h = (uint32_t)((y1 - y0) * PIXELS_PER_WAVELENGTH);
    for (j = 0; j < r->ny; j++)
        for (i = 0; i < r->nx; i++)
            if (r->y_edges[j] >= y0 && r->y_edges[j + 1] <= y1 && r->x_edges[i] >= x0 &&
                r->x_edges[i + 1] <= x1 && r->field_abs[j * r->nx + i] > vmax)
                vmax = r->field_abs[j * r->nx + i];
    rgb = (unsigned char *)malloc((size_t)w * h * 3);
    if (!rgb)
        return 1;
    for (py = 0; py < h; py++) {
        double y = y1 - (py + 0.5) / PIXELS_PER_WAVELENGTH;
        j = find_cell(r->y_edges, r->ny, y);
        for (px = 0; px < w; px++) {
            double x = x0 + (px + 0.5) / PIXELS_PER_WAVELENGTH, a = fabs(x);
            unsigned char *p = rgb + 3 * ((size_t)py * w + px);
            i = find_cell(r->x_edges, r->nx, x);
            colour(vmax > 0 ? r->field_abs[j * r->nx + i] / vmax : 0, p);
            if (fabs(a - c->gap / 2) < 0.5 / PIXELS_PER_WAVELENGTH ||
                fabs(a - c->gap / 2 - c->core_width) < 0.5 / PIXELS_PER_WAVELENGTH)
                p[0] = p[1] = p[2] = 255;
        }
    }
    st = svam_io_write_png(ctx, path, w, h, rgb);
    free(rgb);
    return st != SVAM_OK;
}

static void print_number(double v)
{
    if (isinf(v))
        printf("\"inf\"");
    else
        printf("%.6g", v);
}

int svam_cli_coupler(int argc, char **argv)
{
    svam_em_coupler base, cs[N_CASES];
    svam_em_coupler_options o;
    svam_em_coupler_result res[N_CASES];
    const char *names[N_CASES] = {"air", "eps2", "eps_e", "eps_o", "NUM", "layers"};
    double ex[N_CASES], ey[N_CASES], exact[N_CASES], eps_e, eps_o, t0;
    const char *outdir = NULL;
    int json = 0, k, a, failed = 0;
    svam_ctx ctx;
    svam_em_coupler_init(&base, 1);
    svam_em_coupler_options_init(&o);
    for (a = 1; a < argc; a++) {
        const char *s = argv[a], *v = a + 1 < argc ? argv[a + 1] : NULL;
        int ok = 1;
        if (!strcmp(s, "--help") || !strcmp(s, "-h")) {
            coupler_usage(stdout);
            return 0;
        } else if (!strcmp(s, "--json")) {
            json = 1;
            continue;
        } else if (!strcmp(s, "-o")) {
            if (!v) {
                fprintf(stderr, "svam coupler: -o needs a directory\n");
                return 2;
            }
            outdir = v;
        } else if (!strcmp(s, "--core-eps")) {
            ok = parse_num(s, v, &base.core_eps);
        } else if (!strcmp(s, "--core-width")) {
            ok = parse_num(s, v, &base.core_width);
        } else if (!strcmp(s, "--gap")) {
            ok = parse_num(s, v, &base.gap);
        } else if (!strcmp(s, "--eps1")) {
            ok = parse_num(s, v, &base.eps1);
        } else if (!strcmp(s, "--eps2")) {
            ok = parse_num(s, v, &base.eps2);
        } else if (!strcmp(s, "--fill")) {
            ok = parse_num(s, v, &base.fill) && base.fill < 1;
            if (!ok && v)
                fprintf(stderr, "svam coupler: --fill must be in (0, 1)\n");
        } else if (!strcmp(s, "--period")) {
            ok = parse_num(s, v, &base.period);
        } else if (!strcmp(s, "--dx")) {
            ok = parse_num(s, v, &o.dx);
        } else if (!strcmp(s, "--dy")) {
            ok = parse_num(s, v, &o.dy);
        } else {
            fprintf(stderr, "svam coupler: unknown option '%s' (try --help)\n", s);
            return 2;
        }
        if (!ok)
            return 2;
        a++;
    }
    if (outdir && mkdir(outdir, 0777) && errno != EEXIST) {
        fprintf(stderr, "svam coupler: cannot create %s: %s\n", outdir, strerror(errno));
        return 2;
    }
    eps_e = 1 / (base.fill / base.eps1 + (1 - base.fill) / base.eps2);
    eps_o = base.fill * base.eps1 + (1 - base.fill) * base.eps2;
    ex[0] = ey[0] = 1;
    ex[1] = ey[1] = base.eps2;
    ex[2] = ey[2] = eps_e;
    ex[3] = ey[3] = eps_o;
    ex[4] = ex[5] = eps_e;
    ey[4] = ey[5] = eps_o;
    o.want_field = outdir != NULL;
    svam_ctx_init(&ctx);
    t0 = (double)clock() / CLOCKS_PER_SEC;
    memset(res, 0, sizeof res);
    for (k = 0; k < N_CASES; k++) {
        cs[k] = base;
        cs[k].cladding = k == 5 ? SVAM_EM_LAYERS : SVAM_EM_UNIFORM;
        cs[k].eps_x = ex[k];
        cs[k].eps_y = ey[k];
        exact[k] = NAN;
        if (svam_em_coupler_exact(&ctx, &cs[k], &exact[k], NULL, NULL) != SVAM_OK ||
            svam_em_coupler_run(&ctx, &cs[k], &o, &res[k]) != SVAM_OK) {
            fprintf(stderr, "svam coupler: %s: %s\n", names[k], ctx.message);
            failed = 1;
            break;
        }
    }
    /* pictures only once every case ran: no partial set of files */
    for (k = 0; outdir && !failed && k < N_CASES; k++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/coupler_%s.png", outdir, names[k]);
        if (write_picture(&ctx, path, &cs[k], &res[k])) {
            fprintf(stderr, "svam coupler: cannot write %s: %s\n", path, ctx.message);
            failed = 2;
        }
    }
    if (!failed && json) {
        printf("{\"wavelength\":1,\"cases\":[");
        for (k = 0; k < N_CASES; k++) {
            printf("%s{\"name\":\"%s\",\"eps_x\":%.6g,\"eps_y\":%.6g,\"coupling_length\":",
                   k ? "," : "", names[k], ex[k], ey[k]);
            print_number(res[k].coupling_length);
            printf(",\"max_transfer\":%.6g}", res[k].max_transfer);
        }
        printf("]}\n");
    } else if (!failed) {
        printf("directional coupler: core eps %g, width %g, gap %g (wavelengths); layers eps1 %g "
               "/ eps2 %g, fill %g, period %g\n", base.core_eps, base.core_width, base.gap,
               base.eps1, base.eps2, base.fill, base.period);
        printf("%-8s %8s %8s %12s %12s %9s\n", "case", "eps_x", "eps_y", "L_c (FDFD)",
               "L_c (exact)", "transfer");
        for (k = 0; k < N_CASES; k++)
            printf("%-8s %8.4g %8.4g %12.4g %12.4g %9.3f\n", names[k], ex[k], ey[k],
                   res[k].coupling_length, exact[k], res[k].max_transfer);
        for (k = 4; k < N_CASES; k++) {
            int q;
            printf("%s / homogeneous:", names[k]);
            for (q = 0; q < 4; q++)
                printf(" %s %.2f", names[q], res[k].coupling_length / res[q].coupling_length);
            printf("\n");
        }
        printf("%.1f s CPU; lengths in free-space wavelengths\n",
               (double)clock() / CLOCKS_PER_SEC - t0);
    }
    for (k = 0; k < N_CASES; k++)
        svam_em_coupler_result_free(&ctx, &res[k]);
    return failed;
}
