/* tests/layers/test_layers.c — interval volumes: each material solid closed, outward,
 * 2-manifold (counted by index), free of degenerate/duplicate triangles; volumes against
 * the exact per-tet formula (independent long-double evaluation) and analytic slabs;
 * provenance; ties at vertex values; allocation-failure injection.
 * Based on: the truncated-power volume formula (docs/design.md §5) as the independent oracle,
 * the divergence theorem for mesh volumes, edge/fan counting for manifoldness. */
#include "harness.h"
#include "layers_grid.h"
#include "svam/layers.h"
#include "svam/tet.h"
#ifdef SVAM_TEST_HAVE_DIAGNOSE
#include "svam/mesh.h"
#endif
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- Synthetic tet meshes --------------------------------------------------------- */

static grid_rng rng;

static double rnd(void)
{
    return grid_rnd(&rng);
}

#define orient grid_orient

/* Tets whose cell lies in [lo, hi)³ (in cell units) are out of the domain. */
static uint8_t *hole_domain(int n, int lo, int hi)
{
    uint8_t *d = (uint8_t *)malloc(6 * (size_t)n * n * n);
    int i, j, k, s;
    size_t t = 0;
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)
                for (s = 0; s < 6; s++)
                    d[t++] = !(i >= lo && i < hi && j >= lo && j < hi && k >= lo && k < hi);
    return d;
}

/* ---- Independent checks ----------------------------------------------------------- */

/* Fraction of a tet with f < c by the truncated-power formula (distinct values only). */
static long double formula_fraction(const double f[4], double c)
{
    long double s = 0;
    int i, j;
    for (i = 0; i < 4; i++) {
        long double d = (long double)c - f[i], den = 1;
        if (d <= 0)
            continue;
        for (j = 0; j < 4; j++)
            if (j != i)
                den *= (long double)f[j] - f[i];
        s += d * d * d / den;
    }
    return s;
}

static double tet_vol(const svam_tetmesh *m, size_t t)
{
    const uint32_t *q = m->T + 4 * t;
    return orient(m->V + 3 * q[0], m->V + 3 * q[1], m->V + 3 * q[2], m->V + 3 * q[3]) / 6.0;
}

/* Σ over domain tets of the band volumes from the formula, for distinct vertex values. */
static void formula_bands(const svam_tetmesh *m, const double *u, const uint8_t *dom,
                          const double *lev, size_t nlev, long double *band)
{
    size_t t, j;
    for (j = 0; j <= nlev; j++)
        band[j] = 0;
    for (t = 0; t < m->nt; t++) {
        double f[4], v = tet_vol(m, t);
        long double prev = 0;
        int i;
        if (dom && !dom[t])
            continue;
        for (i = 0; i < 4; i++)
            f[i] = u[m->T[4 * t + (size_t)i]];
        for (j = 0; j < nlev; j++) {
            long double fr = formula_fraction(f, lev[j]);
            band[j] += v * (fr - prev);
            prev = fr;
        }
        band[nlev] += v * (1 - prev);
    }
}

/* Σ det[a−o, b−o, c−o]/6 with o the first vertex (the mesh may sit far from 0). */
static double mesh_volume(const svam_mesh *s)
{
    long double vol = 0;
    size_t t;
    for (t = 0; t < s->nt; t++) {
        const double *a = s->V + 3 * s->T[3 * t], *b = s->V + 3 * s->T[3 * t + 1];
        const double *c = s->V + 3 * s->T[3 * t + 2];
        vol += orient(s->V, a, b, c) / 6.0;
    }
    return (double)vol;
}

typedef struct dedge {
    uint32_t a, b, t;
} dedge;

static int dedge_cmp(const void *x, const void *y)
{
    const dedge *p = (const dedge *)x, *q = (const dedge *)y;
    uint32_t pa = p->a < p->b ? p->a : p->b, pb = p->a < p->b ? p->b : p->a;
    uint32_t qa = q->a < q->b ? q->a : q->b, qb = q->a < q->b ? q->b : q->a;
    if (pa != qa)
        return pa < qa ? -1 : 1;
    if (pb != qb)
        return pb < qb ? -1 : 1;
    return p->t < q->t ? -1 : (p->t > q->t);
}

static int same_edge(const dedge *p, const dedge *q)
{
    return (p->a == q->a && p->b == q->b) || (p->a == q->b && p->b == q->a);
}

/* |a − b| <= tol·max(|a|, |b|) */
#define CHECK_REL(a, b, tol) CHECK_MSG(fabs((a) - (b)) <= (tol) * fmax(fabs(a), fabs(b)), \
                                       "%.17g vs %.17g", (double)(a), (double)(b))

typedef struct tkey {
    uint32_t s[3];
} tkey;

static int tkey_cmp(const void *x, const void *y)
{
    return memcmp(x, y, sizeof(tkey));
}

static double tri_area2(const svam_mesh *s, size_t t)
{
    const double *a = s->V + 3 * s->T[3 * t], *b = s->V + 3 * s->T[3 * t + 1];
    const double *c = s->V + 3 * s->T[3 * t + 2];
    double x[3], y[3], z[3];
    int k;
    for (k = 0; k < 3; k++) {
        x[k] = b[k] - a[k];
        y[k] = c[k] - a[k];
    }
    z[0] = x[1] * y[2] - x[2] * y[1];
    z[1] = x[2] * y[0] - x[0] * y[2];
    z[2] = x[0] * y[1] - x[1] * y[0];
    return z[0] * z[0] + z[1] * z[1] + z[2] * z[2];
}

/* Closed, oriented 2-manifold by index: every edge used exactly twice, in opposite
 * directions; every vertex has one fan; no repeated-vertex, zero-area or duplicate
 * triangle. Returns the number of defects found. */
static int check_manifold(const svam_mesh *s)
{
    size_t ne = 3 * s->nt, i, j, defects = 0;
    dedge *e = (dedge *)malloc((ne ? ne : 1) * sizeof *e);
    tkey *k = (tkey *)malloc((s->nt ? s->nt : 1) * sizeof *k);
    uint32_t *fan_next = (uint32_t *)malloc((ne ? ne : 1) * sizeof(uint32_t));
    uint8_t *seen = (uint8_t *)calloc(ne ? ne : 1, 1);
    size_t *fans = (size_t *)calloc(s->nv ? s->nv : 1, sizeof(size_t));
    for (i = 0; i < s->nt; i++) {
        uint32_t *T = s->T + 3 * i, x;
        int c;
        if (T[0] == T[1] || T[1] == T[2] || T[0] == T[2] || !(tri_area2(s, i) > 0)) {
            if (getenv("LAYERS_DEBUG"))
                fprintf(stderr, "triangle %zu degenerate: %u %u %u, first at (%.17g %.17g %.17g)\n",
                        i, T[0], T[1], T[2], s->V[3 * T[0]], s->V[3 * T[0] + 1],
                        s->V[3 * T[0] + 2]);
            defects++;
        }
        for (c = 0; c < 3; c++) {
            e[3 * i + (size_t)c].a = T[c];
            e[3 * i + (size_t)c].b = T[(c + 1) % 3];
            e[3 * i + (size_t)c].t = (uint32_t)(3 * i + (size_t)c);
            k[i].s[c] = T[c];
        }
        for (c = 0; c < 2; c++)
            for (j = 0; j + 1 < 3 - (size_t)c; j++)
                if (k[i].s[j] > k[i].s[j + 1]) {
                    x = k[i].s[j];
                    k[i].s[j] = k[i].s[j + 1];
                    k[i].s[j + 1] = x;
                }
    }
    qsort(k, s->nt, sizeof *k, tkey_cmp);
    for (i = 1; i < s->nt; i++)
        if (tkey_cmp(&k[i], &k[i - 1]) == 0) {
            if (getenv("LAYERS_DEBUG"))
                fprintf(stderr, "duplicate triangle %u %u %u\n", k[i].s[0], k[i].s[1], k[i].s[2]);
            defects++;
        }
    qsort(e, ne, sizeof *e, dedge_cmp);
    {
        int valid = 1;
        for (i = 0; i < ne; i = j) {
            for (j = i + 1; j < ne && same_edge(&e[j], &e[i]); j++)
                ;
            if (j - i != 2 || e[i].a != e[i + 1].b) {
                if (getenv("LAYERS_DEBUG"))
                    fprintf(stderr, "edge %u-%u used %zu times\n", e[i].a, e[i].b, j - i);
                defects++;
                valid = 0;
                continue;
            }
            /* h runs a→b, g runs b→a. Around a, the corner of h's triangle is followed
             * by the corner at a of g's triangle (the one after g); around b, g's corner
             * is followed by the corner after h. Each corner's outgoing half-edge is in
             * exactly one group, so each corner gets one successor. */
            fan_next[e[i].t] = e[i + 1].t / 3 * 3 + (e[i + 1].t % 3 + 1) % 3;
            fan_next[e[i + 1].t] = e[i].t / 3 * 3 + (e[i].t % 3 + 1) % 3;
        }
        for (i = 0; valid && i < ne; i++) {
            uint32_t h = (uint32_t)i;
            if (seen[i])
                continue;
            fans[s->T[i]]++;
            while (!seen[h]) {
                seen[h] = 1;
                h = fan_next[h];
            }
        }
        for (i = 0; valid && i < s->nv; i++)
            if (fans[i] != 1) {
                if (getenv("LAYERS_DEBUG"))
                    fprintf(stderr, "vertex %zu has %zu fans\n", i, fans[i]);
                defects++;
            }
    }
    free(e);
    free(k);
    free(fan_next);
    free(seen);
    free(fans);
    return (int)defects;
}

/* Largest point-in-tet and on-level violations of the provenance arrays. */
static double check_provenance(const svam_tetmesh *m, const double *u, const svam_layers_result *r,
                               int k)
{
    const svam_mesh *s = &r->material[k];
    double worst = 0;
    size_t i;
    int c;
    for (i = 0; i < s->nt; i++) {
        const uint32_t *q = m->T + 4 * (size_t)r->tri_tet[k][i];
        double vol = orient(m->V + 3 * q[0], m->V + 3 * q[1], m->V + 3 * q[2], m->V + 3 * q[3]);
        for (c = 0; c < 3; c++) {
            const double *p = s->V + 3 * s->T[3 * i + (size_t)c];
            double b[4], val = 0;
            int j;
            b[0] = orient(p, m->V + 3 * q[1], m->V + 3 * q[2], m->V + 3 * q[3]) / vol;
            b[1] = orient(m->V + 3 * q[0], p, m->V + 3 * q[2], m->V + 3 * q[3]) / vol;
            b[2] = orient(m->V + 3 * q[0], m->V + 3 * q[1], p, m->V + 3 * q[3]) / vol;
            b[3] = orient(m->V + 3 * q[0], m->V + 3 * q[1], m->V + 3 * q[2], p) / vol;
            for (j = 0; j < 4; j++) {
                if (-b[j] > worst)
                    worst = -b[j];
                val += b[j] * u[q[j]];
            }
            if (r->tri_level[k][i] >= 0) {
                double d = fabs(val - r->levels[r->tri_level[k][i]]);
                worst = d > worst ? d : worst;
            } else {
                int face = -1 - r->tri_level[k][i];
                worst = fabs(b[face]) > worst ? fabs(b[face]) : worst;
            }
        }
    }
    return worst;
}

#ifdef SVAM_TEST_HAVE_DIAGNOSE
/* The project's checker (exact, welds by coordinates): number of self-intersecting pairs,
 * or -1 when it cannot run. With strict, also require a valid solid. */
static long diagnose(const svam_mesh *s, int strict)
{
    svam_ctx ctx;
    svam_mesh_report rep;
    svam_ctx_init(&ctx);
    if (s->nt == 0) /* an empty material (N = 1) bounds nothing */
        return 0;
    if (svam_mesh_diagnose(&ctx, s, NULL, &rep) != SVAM_OK)
        return -1;
    if (strict && !svam_mesh_report_is_solid(&rep)) {
        if (getenv("LAYERS_DEBUG")) {
            char buf[256];
            svam_mesh_report_describe(&rep, buf, sizeof buf);
            fprintf(stderr, "diagnose: %s\n", buf);
        }
        return -2;
    }
    return (long)rep.self_intersections;
}
#endif

/* Triangles on tet faces only on domain-boundary faces (internal faces never appear). */
static size_t faces_not_on_boundary(const svam_tetmesh *m, const uint8_t *dom,
                                    const svam_layers_result *r)
{
    svam_ctx ctx;
    uint32_t *nb;
    size_t bad = 0, i;
    int k;
    svam_ctx_init(&ctx);
    if (svam_layers_tet_neighbors(&ctx, m, &nb) != SVAM_OK)
        return (size_t)-1;
    for (k = 0; k < 2; k++)
        for (i = 0; i < r->material[k].nt; i++) {
            int32_t code = r->tri_level[k][i];
            uint32_t o;
            if (code >= 0)
                continue;
            o = nb[4 * (size_t)r->tri_tet[k][i] + (size_t)(-1 - code)];
            if (o != SVAM_LAYERS_NO_TET && (!dom || dom[o]))
                bad++;
        }
    svam_layers_neighbors_free(&ctx, nb);
    return bad;
}

typedef struct ctri {
    double p[9];    /* the three corners, rotated so the smallest comes first */
} ctri;

static int ctri_cmp(const void *x, const void *y)
{
    const double *a = ((const ctri *)x)->p, *b = ((const ctri *)y)->p;
    int i;
    for (i = 0; i < 9; i++)
        if (a[i] != b[i])
            return a[i] < b[i] ? -1 : 1;
    return 0;
}

/* The level-surface triangles of material k, by coordinates, reversed when flip. */
static size_t level_tris(const svam_layers_result *r, int k, int flip, ctri *out)
{
    const svam_mesh *s = &r->material[k];
    size_t i, n = 0;
    for (i = 0; i < s->nt; i++) {
        const double *c[3];
        int j, m = 0;
        if (r->tri_level[k][i] < 0)
            continue;
        for (j = 0; j < 3; j++)
            c[j] = s->V + 3 * s->T[3 * i + (size_t)(flip ? 2 - j : j)];
        for (j = 1; j < 3; j++)
            if (c[j][0] < c[m][0] || (c[j][0] == c[m][0] && (c[j][1] < c[m][1] ||
                (c[j][1] == c[m][1] && c[j][2] < c[m][2]))))
                m = j;
        for (j = 0; j < 3; j++)
            memcpy(out[n].p + 3 * j, c[(m + j) % 3], 3 * sizeof(double));
        n++;
    }
    qsort(out, n, sizeof *out, ctri_cmp);
    return n;
}

/* Generic fields: the interfaces of the two solids coincide with opposite orientation. */
static int interfaces_match(const svam_layers_result *r)
{
    ctri *a = (ctri *)malloc((r->material[0].nt + 1) * sizeof *a);
    ctri *b = (ctri *)malloc((r->material[1].nt + 1) * sizeof *b);
    size_t na = level_tris(r, 0, 0, a), nb = level_tris(r, 1, 1, b);
    int ok = na == nb && (na == 0 || memcmp(a, b, na * sizeof *a) == 0);
    free(a);
    free(b);
    return ok;
}

/* Everything a result must satisfy, against the mesh, field and expected levels.
 * distinct: the field has distinct values per tet (formula and interface twins apply);
 * strict_diag: 1 the project's checker must call it a valid solid, 0 only no
 * self-intersections (touching copies weld there), −1 skip the checker. */
static void check_result(const svam_tetmesh *m, const double *u, const uint8_t *dom,
                         const svam_layers_result *r, int distinct, int strict_diag)
{
    double dvol = 0, tol = 1e-9;
    size_t t, j;
    int k;
    for (t = 0; t < m->nt; t++)
        if (!dom || dom[t])
            dvol += tet_vol(m, t);
    CHECK_NEAR(r->volume[0] + r->volume[1], dvol, 1e-12);
    CHECK_NEAR(r->domain_volume, dvol, 1e-12);
    CHECK(r->nbands == r->nlevels + 1);
    CHECK(faces_not_on_boundary(m, dom, r) == 0);
    if (distinct)
        CHECK(interfaces_match(r));
    for (k = 0; k < 2; k++) {
        double mv = mesh_volume(&r->material[k]);
        int defects = check_manifold(&r->material[k]);
        CHECK_MSG(defects == 0, "material %d: %d manifold defects", k + 1, defects);
        CHECK_MSG(fabs(mv - r->volume[k]) <= tol * fmax(fabs(mv), fabs(r->volume[k])) +
                      1e-14 * dvol, "material %d: mesh volume %.17g vs %.17g", k + 1, mv,
                  r->volume[k]);
        if (r->volume[k] > 1e-12 * dvol) /* outward: positive volume */
            CHECK(mv > 0);
        CHECK(check_provenance(m, u, r, k) < 1e-9);
#ifdef SVAM_TEST_HAVE_DIAGNOSE
        if (strict_diag >= 0) {
            long si = diagnose(&r->material[k], strict_diag);
            CHECK_MSG(si == 0, "material %d: diagnose %ld", k + 1, si);
        }
#else
        (void)strict_diag;
#endif
    }
    if (distinct) {
        long double *band = (long double *)malloc(r->nbands * sizeof *band);
        formula_bands(m, u, dom, r->levels, r->nlevels, band);
        for (j = 0; j < r->nbands; j++)
            CHECK_MSG(fabs(r->band_volume[j] - (double)band[j]) <=
                          tol * fabs((double)band[j]) + 1e-15 * dvol,
                      "band %zu: %.17g vs formula %.17g", j, r->band_volume[j], (double)band[j]);
        free(band);
    }
}


/* ---- Fixture: a grid, a field, options, a result, a counting allocator ------------ */

typedef struct fixture {
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    double *u;
    uint8_t *dom;
    svam_layers_options o;
    svam_layers_result r;
} fixture;

static void fx_init(fixture *f, int n, double jitter, uint64_t seed)
{
    memset(f, 0, sizeof *f);
    test_ctx_init(&f->ctx, &f->ta);
    rng.state = seed;
    grid_mesh(&f->m, n, jitter, &rng);
    f->u = (double *)calloc(f->m.nv, sizeof *f->u);
    svam_layers_options_init(&f->o);
}

static void fx_done(fixture *f)
{
    svam_layers_result_free(&f->ctx, &f->r);
    CHECK_NO_LEAKS(&f->ta);
    free(f->u);
    free(f->dom);
    grid_free(&f->m);
}

/* u = a·x + b·y + c·z + d at every vertex. */
static void fx_linear(fixture *f, double a, double b, double c, double d)
{
    size_t i;
    for (i = 0; i < f->m.nv; i++)
        f->u[i] = a * f->m.V[3 * i] + b * f->m.V[3 * i + 1] + c * f->m.V[3 * i + 2] + d;
}

/* u = |x − p| + noise·rnd(). */
static void fx_distance(fixture *f, double px, double py, double pz, double noise)
{
    size_t i;
    for (i = 0; i < f->m.nv; i++) {
        double dx = f->m.V[3 * i] - px, dy = f->m.V[3 * i + 1] - py, dz = f->m.V[3 * i + 2] - pz;
        f->u[i] = sqrt(dx * dx + dy * dy + dz * dz) + noise * rnd();
    }
}

/* Build with N layers and fill, expect success, check everything (see check_result). */
static void fx_build(fixture *f, int layers, double fill, int distinct, int strict_diag)
{
    svam_layers_result_free(&f->ctx, &f->r);
    f->o.layers = layers;
    f->o.fill = fill;
    f->o.tet_in_domain = f->dom;
    CHECK_STATUS(svam_layers_build(&f->ctx, &f->m, f->u, &f->o, &f->r), SVAM_OK);
    check_result(&f->m, f->u, f->dom, &f->r, distinct, strict_diag);
}

/* ---- Tests ------------------------------------------------------------------------ */

TEST(layers_fraction_formula_matches_truncated_powers)
{
    int it;
    rng.state = 1;
    for (it = 0; it < 2000; it++) {
        double f[4], c;
        int i;
        for (i = 0; i < 4; i++)
            f[i] = rnd();
        c = rnd() * 1.2 - 0.1;
        CHECK_NEAR(svam_layers_fraction_below(f, c), (double)formula_fraction(f, c), 1e-9);
    }
    {
        double f[4] = {0.2, 0.2, 0.7, 0.7};
        CHECK_NEAR(svam_layers_fraction_below(f, 0.45), 0.5, 1e-15);
        CHECK(svam_layers_fraction_below(f, 0.2) == 0.0);
        CHECK(svam_layers_fraction_below(f, 0.7) == 1.0);
    }
    {   /* all equal: a step */
        double f[4] = {0.5, 0.5, 0.5, 0.5};
        CHECK(svam_layers_fraction_below(f, 0.5) == 0.0);
        CHECK(svam_layers_fraction_below(f, 0.50001) == 1.0);
    }
}

TEST(layers_linear_field_gives_slabs_with_analytic_volumes)
{
    fixture f;
    size_t j;
    fx_init(&f, 7, 0.2, 7);
    fx_linear(&f, 0.5, 0, 0, 0);
    f.o.u_max = 0.5;
    fx_build(&f, 5, 0.5, 0, 1);
    CHECK(f.r.nlevels == 4 && f.r.nbands == 5);
    for (j = 0; j < f.r.nbands; j++) {
        CHECK_NEAR(f.r.band_volume[j], 0.2, 1e-12);
        CHECK_NEAR(f.r.band_thickness_max[j], 0.2, 1e-12); /* slabs 0.2 thick */
        CHECK_NEAR(f.r.band_thickness_mean[j], 0.2, 1e-12);
        CHECK(SVAM_LAYERS_BAND_MATERIAL(j) == (j % 2 ? 2 : 1));
    }
    CHECK_NEAR(f.r.volume[0], 0.6, 1e-12);
    CHECK_NEAR(f.r.volume[1], 0.4, 1e-12);
    fx_done(&f);
}

TEST(layers_fill_03_gives_material1_fraction_03)
{
    fixture f;
    long double band[8];
    double v1 = 0;
    size_t i;
    fx_init(&f, 6, 0.25, 8);
    fx_linear(&f, 0, 0, 1, 0); /* slabs along z: analytic */
    fx_build(&f, 4, 0.3, 0, 1);
    CHECK(f.r.nlevels == 3);
    CHECK_NEAR(f.r.volume[0], 0.3, 1e-12);
    CHECK_NEAR(f.r.band_volume[0], 0.15, 1e-12);
    CHECK_NEAR(f.r.band_volume[1], 0.35, 1e-12);
    for (i = 0; i < f.m.nv; i++) /* a random field: the formula's fraction */
        f.u[i] = rnd();
    fx_build(&f, 4, 0.3, 1, 1);
    formula_bands(&f.m, f.u, NULL, f.r.levels, f.r.nlevels, band);
    for (i = 0; i < f.r.nbands; i += 2)
        v1 += (double)band[i];
    CHECK_NEAR(f.r.volume[0], v1, 1e-9);
    fx_done(&f);
}

TEST(layers_distance_field_gives_closed_spherical_shells)
{
    fixture f;
    fx_init(&f, 10, 0.2, 9);
    fx_distance(&f, 0.4321, 0.5234, 0.4711, 0);
    f.o.u_max = 0.9; /* inner shells inside the cube, the outer ones clipped by it */
    fx_build(&f, 6, 0.5, 1, 1);
    CHECK(f.r.nlevels == 5);
    CHECK(f.r.material[0].nt > 0 && f.r.material[1].nt > 0);
    /* the ball of the first two bands (radius 0.3) is about 4/3 π r³ (P1 interpolation
     * of a convex function overestimates it, so the ball is slightly smaller) */
    CHECK_REL(f.r.band_volume[0] + f.r.band_volume[1], 4.0 / 3.0 * 3.14159265358979 * 0.027, 0.1);
    fx_done(&f);
}

TEST(layers_random_field_matches_formula_and_closes)
{
    fixture f;
    size_t i;
    int n;
    fx_init(&f, 6, 0.25, 10);
    for (i = 0; i < f.m.nv; i++)
        f.u[i] = rnd();
    for (n = 1; n <= 7; n += 3) {
        fx_build(&f, n, n == 7 ? 0.35 : 0.5, 1, 1);
        if (n == 1)
            CHECK(f.r.material[1].nt == 0 && f.r.nbands == 1);
    }
    /* a ragged domain: its boundary pinches at edges and vertices (no ties) */
    f.dom = (uint8_t *)malloc(f.m.nt);
    for (i = 0; i < f.m.nt; i++)
        f.dom[i] = rnd() < 0.7;
    fx_build(&f, 4, 0.5, 1, 0);
    fx_done(&f);
}

TEST(layers_cube_minus_inner_cube_domain_is_closed_and_exact)
{
    fixture f;
    fx_init(&f, 8, 0.0, 11);
    f.dom = hole_domain(8, 2, 6);
    fx_distance(&f, 0.5, 0.5, 0.5, 1e-3);
    f.o.u_min = 0.2;
    f.o.u_max = 0.8;
    fx_build(&f, 5, 0.5, 1, 1);
    CHECK_NEAR(f.r.domain_volume, 1.0 - 0.125, 1e-12);
    fx_done(&f);
}

TEST(layers_levels_through_vertices_still_give_valid_solids)
{
    fixture f;
    size_t i;
    int it;
    fx_init(&f, 6, 0.0, 12);
    for (it = 0; it < 4; it++) {
        for (i = 0; i < f.m.nv; i++) {
            if (it == 0) /* integer planes: every level lies on grid planes */
                f.u[i] = (double)(i % 7) / 6.0;
            else if (it == 1) /* diagonal planes through vertices */
                f.u[i] = (double)((i % 7) + (i / 7) % 7 + i / 49) / 18.0;
            else /* random integer values: saddles, touching layers, flat tets */
                f.u[i] = (double)(int)(rnd() * 7) / 6.0;
        }
        fx_build(&f, it == 3 ? 6 : 3, 0.5, 0, 0);
        if (it == 0)
            CHECK_NEAR(f.r.band_volume[0], 1.0 / 3.0, 1e-12);
    }
    fx_done(&f);
}

TEST(layers_random_ties_over_many_seeds_stay_closed_and_manifold)
{
    int seed;
    for (seed = 0; seed < 40; seed++) {
        fixture f;
        int n = 3 + seed % 4, vals = 2 + seed % 5;
        size_t i, t;
        fx_init(&f, n, seed % 2 ? 0.2 : 0.0, 1000 + (uint64_t)seed);
        f.dom = (uint8_t *)malloc(f.m.nt);
        for (i = 0; i < f.m.nv; i++) /* values on the levels of N = vals − 1 ... */
            f.u[i] = (double)(int)(rnd() * vals) / (vals - 1);
        for (t = 0; t < f.m.nt; t++) /* ... and a ragged domain */
            f.dom[t] = seed % 3 == 0 ? 1 : rnd() < 0.8;
        fx_build(&f, vals - 1, 0.5, 0, seed % 4 ? -1 : 0);
        fx_done(&f);
    }
}

/* x-index of grid vertex v of an n-grid. */
static int grid_i(size_t v, int n)
{
    return (int)(v % (size_t)(n + 1));
}

TEST(layers_points_rounding_onto_a_vertex_become_that_vertex)
{
    fixture f;
    size_t i;
    int run, bad;
    for (run = 0; run < 2; run++) {
        fx_init(&f, 2, 0.0, 0);
        for (i = 0; i < f.m.nv; i++) {
            int gi = grid_i(i, 2);
            f.m.V[3 * i] += 1000; /* ulp 1e-13: t = 1e-16 or 1 − 2e-16 rounds onto an end */
            if (run == 0) /* just below the level at x = 1000, well above elsewhere */
                f.u[i] = gi == 0 ? 1.0 - 0x1p-53 : 2.0;
            else /* just above at x = 1000.5, 0 at x = 1001 */
                f.u[i] = gi == 1 ? 1.0 + 0x1p-52 : gi == 0 ? 2.0 : 0.0;
        }
        f.o.u_max = 2.0; /* N = 2: the single level u = 1 */
        fx_build(&f, 2, 0.5, 0, 0);
        CHECK(f.r.nlevels == 1 && f.r.levels[0] == 1.0);
        for (i = bad = 0; i < 2; i++) { /* no point strictly inside a grid edge */
            size_t v;
            for (v = 0; v < f.r.material[i].nv; v++) {
                double x = f.r.material[i].V[3 * v] - 1000;
                bad += x != 0 && x != 0.5 && x != 1;
            }
        }
        CHECK(bad == 0);
        fx_done(&f);
    }
}

TEST(layers_domain_touching_along_edge_and_vertex_is_split_per_shell)
{
    fixture f;
    size_t t;
    int n = 4;
    fx_init(&f, n, 0.0, 0);
    f.dom = (uint8_t *)calloc(f.m.nt, 1);
    /* cell (1,1,1) touches (2,2,1) along an edge, (0,0,0) and (2,0,2) at a vertex */
    for (t = 0; t < f.m.nt; t++) {
        size_t c = t / 6;
        int i0 = (int)(c % n), j0 = (int)(c / n % n), k0 = (int)(c / n / n);
        f.dom[t] = (i0 == 1 && j0 == 1 && k0 == 1) || (i0 == 2 && j0 == 2 && k0 == 1) ||
                   (i0 == 2 && j0 == 0 && k0 == 2) || (i0 == 0 && j0 == 0 && k0 == 0);
    }
    fx_linear(&f, 0.3, 0.2, 0.45, 0.01);
    fx_build(&f, 1, 0.5, 0, 0);
    CHECK_NEAR(f.r.volume[0], 4.0 / 64.0, 1e-12);
    CHECK(f.r.material[0].nt == 4 * 12);
    CHECK(f.r.material[0].nv == 4 * 8);
    fx_build(&f, 4, 0.5, 1, 0);
    fx_done(&f);
}

TEST(layers_odd_layer_count_ends_with_a_half_period)
{
    fixture f;
    fx_init(&f, 5, 0.0, 0);
    fx_linear(&f, 0, 0.999, 0, 0.0003);
    fx_build(&f, 3, 0.25, 0, 1);
    /* levels 2f/3, 2/3, (2+2f)/3: the last half period is split too */
    CHECK(f.r.nlevels == 3);
    CHECK_NEAR(f.r.levels[0], 0.5 / 3, 1e-15);
    CHECK_NEAR(f.r.levels[1], 2.0 / 3, 1e-15);
    CHECK_NEAR(f.r.levels[2], 2.5 / 3, 1e-15);
    fx_build(&f, 3, 0.75, 0, 1);
    CHECK(f.r.nlevels == 2); /* (2+1.5)/3 > 1: the last band is all material 1 */
    CHECK_NEAR(f.r.volume[0], (0.5 - 0.0003) / 0.999 + (1 - (2.0 / 3 - 0.0003) / 0.999), 1e-12);
    fx_done(&f);
}

/* Σ of the x-component of the area vectors; *all_flat: every vertex has x == x0. */
static double area_x(const svam_mesh *s, double x0, int *all_flat, int *all_positive)
{
    double area = 0;
    size_t i;
    *all_flat = *all_positive = 1;
    for (i = 0; i < s->nt; i++) {
        const double *a = s->V + 3 * s->T[3 * i], *b = s->V + 3 * s->T[3 * i + 1];
        const double *c = s->V + 3 * s->T[3 * i + 2];
        double nx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
        *all_positive &= nx > 0;
        *all_flat &= fabs(a[0] - x0) < 1e-12 && fabs(b[0] - x0) < 1e-12 && fabs(c[0] - x0) < 1e-12;
        area += nx / 2;
    }
    return area;
}

TEST(layers_isosurface_of_linear_field_is_a_flat_open_square)
{
    fixture f;
    svam_mesh s;
    int flat, positive;
    fx_init(&f, 5, 0.2, 13);
    fx_linear(&f, 1, 0, 0, 0);
    CHECK_STATUS(svam_layers_isosurface(&f.ctx, &f.m, f.u, 0.37, NULL, &s), SVAM_OK);
    CHECK(s.nt > 0);
    CHECK_NEAR(area_x(&s, 0.37, &flat, &positive), 1.0, 1e-12);
    CHECK(flat && positive); /* normal towards increasing u */
    svam_mesh_free(&f.ctx, &s);
    /* a level through the vertices of the plane x = 0.6: still the full area, once */
    CHECK_STATUS(svam_layers_isosurface(&f.ctx, &f.m, f.u, 0.6, NULL, &s), SVAM_OK);
    CHECK_NEAR(area_x(&s, 0.6, &flat, &positive), 1.0, 1e-12);
    CHECK(flat && positive);
    svam_mesh_free(&f.ctx, &s);
    /* only the tets of cells with z-index < 2 (of 5): 2/5 of the square */
    {
        size_t t;
        f.dom = (uint8_t *)malloc(f.m.nt);
        for (t = 0; t < f.m.nt; t++)
            f.dom[t] = t / 6 / 25 < 2;
        CHECK_STATUS(svam_layers_isosurface(&f.ctx, &f.m, f.u, 0.37, f.dom, &s), SVAM_OK);
        CHECK_NEAR(area_x(&s, 0.37, &flat, &positive), 0.4, 1e-2);
        CHECK(flat && positive);
        svam_mesh_free(&f.ctx, &s);
    }
    fx_done(&f);
}

TEST(layers_neighbors_are_symmetric_and_boundary_count_is_right)
{
    fixture f;
    uint32_t *nb;
    size_t t, nbound = 0;
    int i, j;
    fx_init(&f, 4, 0.0, 0);
    CHECK_STATUS(svam_layers_tet_neighbors(&f.ctx, &f.m, &nb), SVAM_OK);
    for (t = 0; t < f.m.nt; t++)
        for (i = 0; i < 4; i++) {
            uint32_t o = nb[4 * t + (size_t)i];
            int back = 0;
            if (o == SVAM_LAYERS_NO_TET) {
                nbound++;
                continue;
            }
            for (j = 0; j < 4; j++)
                back += nb[4 * (size_t)o + (size_t)j] == t;
            CHECK(back == 1);
        }
    CHECK(nbound == 6 * 2 * 16);
    svam_layers_neighbors_free(&f.ctx, nb);
    f.m.T[4 * 5 + 1] = f.m.T[4 * 5];
    CHECK_STATUS(svam_layers_tet_neighbors(&f.ctx, &f.m, &nb), SVAM_E_BAD_MESH);
    CHECK(nb == NULL);
    fx_done(&f);
}

/* ---- Face adjacency against brute force ------------------------------------------ */

static void sorted_face(const uint32_t *q, int i, uint32_t s[3])
{
    int k, n = 0;
    for (k = 0; k < 4; k++)
        if (k != i)
            s[n++] = q[k];
    for (k = 0; k < 2; k++) {
        int j;
        for (j = 0; j < 2 - k; j++)
            if (s[j] > s[j + 1]) {
                uint32_t x = s[j];
                s[j] = s[j + 1];
                s[j + 1] = x;
            }
    }
}

/* nb[4t+i] = the one other tet with the same vertex triple as face i of t, found by
 * comparing every pair of faces; *overshared counts faces found in three or more tets. */
static uint32_t *brute_neighbors(const svam_tetmesh *m, size_t *overshared)
{
    size_t nf = 4 * m->nt, f, g;
    uint32_t *key = (uint32_t *)malloc(3 * nf * sizeof *key + 1);
    uint32_t *nb = (uint32_t *)malloc(nf * sizeof *nb + 1);
    *overshared = 0;
    for (f = 0; f < nf; f++)
        sorted_face(m->T + 4 * (f / 4), (int)(f % 4), key + 3 * f);
    for (f = 0; f < nf; f++) {
        size_t same = 0;
        nb[f] = SVAM_LAYERS_NO_TET;
        for (g = 0; g < nf; g++)
            if (g / 4 != f / 4 && memcmp(key + 3 * f, key + 3 * g, 3 * sizeof *key) == 0) {
                nb[f] = (uint32_t)(g / 4);
                same++;
            }
        *overshared += same > 1;
    }
    free(key);
    return nb;
}

static void shuffle_u32(uint32_t *a, size_t n)
{
    size_t i;
    for (i = n; i > 1; i--) {
        size_t j = (size_t)(rnd() * (double)i);
        uint32_t x = a[i - 1];
        a[i - 1] = a[j];
        a[j] = x;
    }
}

/* Renumber the vertices and reorder the tets at random, and give each tet one of the
 * even permutations of its corners (orientation kept); the adjacency is unchanged up
 * to the renumbering. */
static void shuffle_mesh(svam_tetmesh *m)
{
    uint32_t *vp = (uint32_t *)malloc(m->nv * sizeof *vp), *tp = (uint32_t *)malloc(m->nt * sizeof *tp);
    uint32_t *T = (uint32_t *)malloc(4 * m->nt * sizeof *T);
    double *V = (double *)malloc(3 * m->nv * sizeof *V);
    static const int even[4][4] = {{0, 1, 2, 3}, {1, 0, 3, 2}, {2, 3, 0, 1}, {3, 2, 1, 0}};
    size_t i;
    int k;
    for (i = 0; i < m->nv; i++)
        vp[i] = (uint32_t)i;
    for (i = 0; i < m->nt; i++)
        tp[i] = (uint32_t)i;
    shuffle_u32(vp, m->nv);
    shuffle_u32(tp, m->nt);
    for (i = 0; i < m->nv; i++)
        memcpy(V + 3 * vp[i], m->V + 3 * i, 3 * sizeof *V);
    for (i = 0; i < m->nt; i++) {
        int r = (int)(rnd() * 4);
        for (k = 0; k < 4; k++)
            T[4 * tp[i] + (size_t)k] = vp[m->T[4 * i + (size_t)even[r][k]]];
    }
    memcpy(m->V, V, 3 * m->nv * sizeof *V);
    memcpy(m->T, T, 4 * m->nt * sizeof *T);
    free(vp);
    free(tp);
    free(T);
    free(V);
}

/* Close the mesh combinatorially: one new vertex joined to every boundary face (nb
 * gives the boundary). The apex lies in as many tets as there are boundary faces, a
 * large bucket; afterwards no face is on the boundary. */
static void cone_boundary(svam_tetmesh *m, const uint32_t *nb)
{
    size_t f, nt = m->nt, nbound = 0;
    uint32_t apex = (uint32_t)m->nv;
    for (f = 0; f < 4 * nt; f++)
        nbound += nb[f] == SVAM_LAYERS_NO_TET;
    m->T = (uint32_t *)realloc(m->T, 4 * (nt + nbound) * sizeof *m->T);
    m->V = (double *)realloc(m->V, 3 * (m->nv + 1) * sizeof *m->V);
    m->V[3 * apex] = m->V[3 * apex + 1] = m->V[3 * apex + 2] = 2.0;
    m->nv++;
    for (f = 0; f < 4 * nt; f++)
        if (nb[f] == SVAM_LAYERS_NO_TET) {
            uint32_t *q = m->T + 4 * m->nt++;
            sorted_face(m->T + 4 * (f / 4), (int)(f % 4), q);
            q[3] = apex;
        }
}

/* svam_layers_tet_neighbors equals the brute force on m; returns its boundary count. */
static size_t check_against_brute_force(const svam_tetmesh *m)
{
    svam_ctx ctx;
    test_alloc ta;
    uint32_t *nb, *bf;
    size_t over, f, nbound = 0, diff = 0;
    test_ctx_init(&ctx, &ta);
    bf = brute_neighbors(m, &over);
    CHECK(over == 0);
    CHECK_STATUS(svam_layers_tet_neighbors(&ctx, m, &nb), SVAM_OK);
    for (f = 0; nb && f < 4 * m->nt; f++) {
        diff += nb[f] != bf[f];
        nbound += nb[f] == SVAM_LAYERS_NO_TET;
    }
    CHECK_MSG(diff == 0, "%zu of %zu entries differ from the brute force", diff, 4 * m->nt);
    svam_layers_neighbors_free(&ctx, nb);
    CHECK_NO_LEAKS(&ta);
    free(bf);
    return nbound;
}

TEST(layers_neighbors_equal_brute_force_on_shuffled_and_coned_grids)
{
    int seed;
    for (seed = 0; seed < 6; seed++) {
        svam_tetmesh m;
        svam_ctx ctx;
        test_alloc ta;
        uint32_t *nb = NULL;
        int n = 2 + seed % 3;
        size_t extra;
        rng.state = 100 + (uint64_t)seed;
        CHECK(grid_mesh(&m, n, 0.2, &rng) == 0);
        if (seed > 0)
            shuffle_mesh(&m);
        CHECK(check_against_brute_force(&m) == 12 * (size_t)n * n);
        test_ctx_init(&ctx, &ta);
        CHECK_STATUS(svam_layers_tet_neighbors(&ctx, &m, &nb), SVAM_OK);
        cone_boundary(&m, nb);
        svam_layers_neighbors_free(&ctx, nb);
        if (seed % 2) /* the apex anywhere in the numbering, or last */
            shuffle_mesh(&m);
        CHECK(check_against_brute_force(&m) == 0);
        /* one more tet on an existing face: that face now has three tets */
        extra = (size_t)(rnd() * (double)m.nt);
        m.T = (uint32_t *)realloc(m.T, 4 * (m.nt + 1) * sizeof *m.T);
        m.V = (double *)realloc(m.V, 3 * (m.nv + 1) * sizeof *m.V);
        memcpy(m.T + 4 * m.nt, m.T + 4 * extra, 3 * sizeof *m.T);
        m.T[4 * m.nt + 3] = (uint32_t)m.nv;
        m.V[3 * m.nv] = m.V[3 * m.nv + 1] = m.V[3 * m.nv + 2] = -1.0;
        m.nv++;
        m.nt++;
        CHECK_STATUS(svam_layers_tet_neighbors(&ctx, &m, &nb), SVAM_E_BAD_MESH);
        CHECK(nb == NULL && strstr(ctx.message, "more than two tets") != NULL);
        CHECK_NO_LEAKS(&ta);
        grid_free(&m);
    }
}

TEST(layers_neighbors_allocation_failure_leaks_nothing)
{
    svam_tetmesh m;
    svam_ctx ctx;
    test_alloc ta;
    uint32_t *nb = NULL;
    long k;
    int done = 0;
    rng.state = 7;
    CHECK(grid_mesh(&m, 3, 0.2, &rng) == 0);
    for (k = 1; k < 100 && !done; k++) {
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_layers_tet_neighbors(&ctx, &m, &nb);
        done = st == SVAM_OK;
        CHECK(st == SVAM_OK || (st == SVAM_E_NOMEM && nb == NULL));
        svam_layers_neighbors_free(&ctx, nb);
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(done && k > 2);
    grid_free(&m);
}

TEST(layers_rejects_bad_options_and_input)
{
    fixture f;
    svam_layers_options o;
    svam_layers_result *r;
    size_t i;
    fx_init(&f, 2, 0.0, 0);
    r = &f.r;
    svam_layers_options_init(&o);
    o.layers = 0;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &o, r), SVAM_E_INVALID_ARG);
    CHECK(strstr(f.ctx.message, "layers") != NULL);
    o.layers = 3;
    o.fill = 1.0;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &o, r), SVAM_E_INVALID_ARG);
    o.fill = 0.5;
    o.u_max = o.u_min;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &o, r), SVAM_E_INVALID_ARG);
    svam_layers_options_init(&o);
    o.struct_size = 3;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &o, r), SVAM_E_INVALID_ARG);
    f.u[3] = NAN;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, NULL, r), SVAM_E_INVALID_ARG);
    CHECK(strstr(f.ctx.message, "vertex 3") != NULL);
    f.u[3] = 0;
    {
        uint32_t *nb = (uint32_t *)calloc(4 * f.m.nt, sizeof *nb);
        nb[9] = (uint32_t)f.m.nt;
        o.struct_size = sizeof o;
        o.neighbors = nb;
        CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &o, r), SVAM_E_INVALID_ARG);
        CHECK(strstr(f.ctx.message, "neighbour 1 of tet 2") != NULL);
        free(nb);
    }
    f.m.T[7] = (uint32_t)f.m.nv;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, NULL, r), SVAM_E_INVALID_ARG);
    CHECK(strstr(f.ctx.message, "tet 1") != NULL);
    for (i = 0; i < sizeof *r; i++)
        CHECK(((unsigned char *)r)[i] == 0);
    fx_done(&f);
}

static int cancel_now(void *user, const char *stage, double fraction)
{
    (void)fraction;
    ++*(int *)user;
    return strcmp(stage, "layers") == 0;
}

TEST(layers_empty_mesh_and_cancellation)
{
    fixture f;
    svam_tetmesh e;
    double dummy = 0;
    int calls = 0;
    fx_init(&f, 3, 0.0, 0);
    memset(&e, 0, sizeof e);
    f.o.layers = 4;
    CHECK_STATUS(svam_layers_build(&f.ctx, &e, &dummy, &f.o, &f.r), SVAM_OK);
    CHECK(f.r.material[0].nt == 0 && f.r.material[1].nt == 0 && f.r.volume[0] == 0 &&
          f.r.nbands == 4);
    svam_layers_result_free(&f.ctx, &f.r);
    fx_linear(&f, 1, 0, 0, 0);
    f.ctx.progress = cancel_now;
    f.ctx.progress_user = &calls;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &f.r), SVAM_E_CANCELLED);
    CHECK(calls == 1 && f.r.material[0].V == NULL && f.r.levels == NULL);
    fx_done(&f);
}

TEST(layers_random_field_on_tetgen_delaunay_mesh)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *pts, *u;
    uint8_t *dom;
    size_t i, n = 1500;
    test_ctx_init(&ctx, &ta);
    if (!svam_tet_available()) {
        CHECK_STATUS(svam_tet_delaunay(&ctx, NULL, 0, &m), SVAM_E_UNSUPPORTED);
        return;
    }
    rng.state = 16;
    pts = (double *)malloc(3 * n * sizeof *pts);
    for (i = 0; i < 3 * n; i++)
        pts[i] = rnd();
    CHECK_STATUS(svam_tet_delaunay(&ctx, pts, n, &m), SVAM_OK);
    u = (double *)malloc(m.nv * sizeof *u);
    dom = (uint8_t *)malloc(m.nt ? m.nt : 1);
    for (i = 0; i < m.nv; i++)
        u[i] = rnd();
    svam_layers_options_init(&o);
    o.layers = 6;
    o.fill = 0.4;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    check_result(&m, u, NULL, &r, 1, 1);
    svam_layers_result_free(&ctx, &r);
    for (i = 0; i < m.nt; i++) { /* the hull minus a ball: a cavity like a component */
        const uint32_t *q = m.T + 4 * i;
        double c[3] = {0, 0, 0};
        int j, k;
        for (j = 0; j < 4; j++)
            for (k = 0; k < 3; k++)
                c[k] += m.V[3 * q[j] + (size_t)k] / 4 - 0.125;
        dom[i] = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] > 0.09;
    }
    o.tet_in_domain = dom;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    check_result(&m, u, dom, &r, 1, 0);
    svam_layers_result_free(&ctx, &r);
    svam_tetmesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
    free(pts);
    free(u);
    free(dom);
}

/* Both results hold byte-identical material meshes. */
static int same_materials(const svam_layers_result *a, const svam_layers_result *b)
{
    int k, same = 1;
    for (k = 0; k < 2; k++) {
        const svam_mesh *x = &a->material[k], *y = &b->material[k];
        same &= x->nv == y->nv && x->nt == y->nt &&
                memcmp(x->V, y->V, 3 * x->nv * sizeof(double)) == 0 &&
                memcmp(x->T, y->T, 3 * x->nt * sizeof(uint32_t)) == 0;
    }
    return same;
}

TEST(layers_output_is_deterministic)
{
    fixture f;
    svam_layers_result a;
    size_t i;
    fx_init(&f, 5, 0.2, 14);
    for (i = 0; i < f.m.nv; i++)
        f.u[i] = (double)(int)(rnd() * 5) / 4.0;
    fx_build(&f, 4, 0.5, 0, -1);
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &a), SVAM_OK);
    CHECK(same_materials(&a, &f.r));
    svam_layers_result_free(&f.ctx, &a);
    fx_done(&f);
}

/* A field whose values sit on the levels 1/3 and 2/3 (N = 3, f = 0.5) at a third of the
 * vertices, off by at most 1e-12: every such vertex has level crossings within ~1e-11
 * of it, and where its neighbours lie on both sides, two sheets of one level pass it. */
static void fx_near_levels(fixture *f)
{
    size_t i;
    for (i = 0; i < f->m.nv; i++) {
        double x = rnd();
        f->u[i] = x < 0.33 ? 1.0 / 3.0 : x < 0.66 ? rnd() : 2.0 / 3.0;
        if (x < 0.33 || x >= 0.66)
            f->u[i] += 1e-12 * (rnd() - 0.5);
    }
}

/* Smallest distance from a level-surface output point that is not a mesh vertex to a
 * corner of the tet it came from. */
static double closest_crossing_to_vertex(const svam_tetmesh *m, const svam_layers_result *r)
{
    double best = HUGE_VAL;
    size_t i;
    int k, c, j;
    for (k = 0; k < 2; k++)
        for (i = 0; i < r->material[k].nt; i++) {
            const uint32_t *q = m->T + 4 * (size_t)r->tri_tet[k][i];
            if (r->tri_level[k][i] < 0)
                continue;
            for (c = 0; c < 3; c++) {
                const double *p = r->material[k].V + 3 * r->material[k].T[3 * i + (size_t)c];
                double d[4];
                int is_corner = 0;
                for (j = 0; j < 4; j++) {
                    const double *v = m->V + 3 * q[j];
                    d[j] = sqrt((p[0] - v[0]) * (p[0] - v[0]) + (p[1] - v[1]) * (p[1] - v[1]) +
                                (p[2] - v[2]) * (p[2] - v[2]));
                    is_corner |= d[j] == 0;
                }
                for (j = 0; j < 4 && !is_corner; j++)
                    best = d[j] < best ? d[j] : best;
                if (is_corner)
                    best = 0;
            }
        }
    return best;
}

TEST(layers_clearance_keeps_every_level_crossing_away_from_mesh_vertices)
{
    fixture f;
    const double clearance = 0.01; /* grid spacing 0.2 */
    double without, with;
    int k;
    fx_init(&f, 5, 0.2, 21);
    fx_near_levels(&f);
    f.o.layers = 3;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &f.r), SVAM_OK);
    without = closest_crossing_to_vertex(&f.m, &f.r);
    CHECK(f.r.values_cleared == 0);
    CHECK_MSG(without < 1e-9, "without clearance the closest crossing is %g", without);
    f.o.level_clearance = clearance;
    svam_layers_result_free(&f.ctx, &f.r);
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &f.r), SVAM_OK);
    with = closest_crossing_to_vertex(&f.m, &f.r);
    CHECK_MSG(with >= 0.5 * clearance, "with clearance %g the closest crossing is %g",
              clearance, with);
    CHECK(f.r.values_cleared > f.m.nv / 2);
    for (k = 0; k < 2; k++) {
        CHECK(check_manifold(&f.r.material[k]) == 0);
        CHECK(fabs(mesh_volume(&f.r.material[k]) - f.r.volume[k]) <= 1e-12);
#ifdef SVAM_TEST_HAVE_DIAGNOSE
        CHECK(diagnose(&f.r.material[k], 1) == 0);
#endif
    }
    CHECK_NEAR(f.r.volume[0] + f.r.volume[1], 1.0, 1e-12);
    fx_done(&f);
}

TEST(layers_clearance_leaves_values_far_from_levels_alone)
{
    fixture f;
    svam_layers_result a;
    fx_init(&f, 4, 0.2, 22);
    fx_distance(&f, 0.43, 0.52, 0.47, 0.01);
    fx_build(&f, 4, 0.5, 1, 1);
    f.o.level_clearance = 1e-9; /* far below every |u − level| / slope here */
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &a), SVAM_OK);
    CHECK(a.values_cleared == 0);
    CHECK(same_materials(&a, &f.r));
    svam_layers_result_free(&f.ctx, &a);
    f.o.level_clearance = -1;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &a), SVAM_E_INVALID_ARG);
    CHECK(strstr(f.ctx.message, "level_clearance") != NULL);
    f.o.level_clearance = NAN;
    CHECK_STATUS(svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &a), SVAM_E_INVALID_ARG);
    fx_done(&f);
}

TEST(layers_allocation_failure_at_every_step_leaks_nothing)
{
    fixture f;
    svam_mesh s;
    size_t i;
    long k, ok_at = 0;
    fx_init(&f, 3, 0.2, 15);
    for (i = 0; i < f.m.nv; i++)
        f.u[i] = (double)(int)(rnd() * 5) / 4.0;
    f.o.layers = 4;
    f.o.level_clearance = 0.01; /* the cleared copy of the field is one more allocation */
    for (k = 1; k < 100000 && !ok_at; k++) {
        svam_status st;
        test_ctx_init(&f.ctx, &f.ta);
        f.ta.fail_at = k;
        st = svam_layers_build(&f.ctx, &f.m, f.u, &f.o, &f.r);
        if (st == SVAM_OK) {
            ok_at = k;
            svam_layers_result_free(&f.ctx, &f.r);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(f.r.material[0].T == NULL && f.r.band_volume == NULL);
        }
        CHECK_NO_LEAKS(&f.ta);
    }
    CHECK(ok_at > 5);
    for (k = 1, ok_at = 0; k < 100000 && !ok_at; k++) {
        svam_status st;
        test_ctx_init(&f.ctx, &f.ta);
        f.ta.fail_at = k;
        st = svam_layers_isosurface(&f.ctx, &f.m, f.u, 0.5, NULL, &s);
        if (st == SVAM_OK) {
            ok_at = k;
            svam_mesh_free(&f.ctx, &s);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
        }
        CHECK_NO_LEAKS(&f.ta);
    }
    CHECK(ok_at > 2);
    fx_done(&f);
}

static const test_case cases[] = {
    T(layers_fraction_formula_matches_truncated_powers),
    T(layers_clearance_keeps_every_level_crossing_away_from_mesh_vertices),
    T(layers_clearance_leaves_values_far_from_levels_alone),
    T(layers_linear_field_gives_slabs_with_analytic_volumes),
    T(layers_fill_03_gives_material1_fraction_03),
    T(layers_distance_field_gives_closed_spherical_shells),
    T(layers_random_field_matches_formula_and_closes),
    T(layers_cube_minus_inner_cube_domain_is_closed_and_exact),
    T(layers_levels_through_vertices_still_give_valid_solids),
    T(layers_random_ties_over_many_seeds_stay_closed_and_manifold),
    T(layers_points_rounding_onto_a_vertex_become_that_vertex),
    T(layers_domain_touching_along_edge_and_vertex_is_split_per_shell),
    T(layers_odd_layer_count_ends_with_a_half_period),
    T(layers_isosurface_of_linear_field_is_a_flat_open_square),
    T(layers_neighbors_are_symmetric_and_boundary_count_is_right),
    T(layers_neighbors_equal_brute_force_on_shuffled_and_coned_grids),
    T(layers_neighbors_allocation_failure_leaks_nothing),
    T(layers_rejects_bad_options_and_input),
    T(layers_empty_mesh_and_cancellation),
    T(layers_random_field_on_tetgen_delaunay_mesh),
    T(layers_output_is_deterministic),
    T(layers_allocation_failure_at_every_step_leaks_nothing),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
