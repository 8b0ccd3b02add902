/* tests/layers/test_layers.c — interval volumes: each material solid closed, outward,
 * 2-manifold (counted by index), free of degenerate/duplicate triangles; volumes against
 * the exact per-tet formula (independent long-double evaluation) and analytic slabs;
 * provenance; ties at vertex values; allocation-failure injection. */
#include "harness.h"
#include "svam/layers.h"
#ifdef SVAM_TEST_HAVE_DIAGNOSE
#include "svam/mesh.h"
#endif
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- Synthetic tet meshes --------------------------------------------------------- */

static uint64_t rng_state;

static double rnd(void) /* deterministic, in [0, 1) */
{
    rng_state = rng_state * 6364136223846793005ull + 1442695040888963407ull;
    return (double)(rng_state >> 11) / 9007199254740992.0;
}

static double orient(const double *a, const double *b, const double *c, const double *d)
{
    double x[3], y[3], z[3];
    int k;
    for (k = 0; k < 3; k++) {
        x[k] = b[k] - a[k];
        y[k] = c[k] - a[k];
        z[k] = d[k] - a[k];
    }
    return x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0]) +
           x[2] * (y[0] * z[1] - y[1] * z[0]);
}

/* Kuhn subdivision of an n³ grid of the unit cube into 6n³ tets; interior vertices moved
 * by up to jitter·h per axis. Tet 6·cell + s belongs to cell (i, j, k). */
static void grid_mesh(svam_tetmesh *m, int n, double jitter)
{
    static const int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    int i, j, k, s, a;
    size_t nv = (size_t)(n + 1) * (n + 1) * (n + 1), t = 0;
    memset(m, 0, sizeof *m);
    m->nv = nv;
    m->nt = 6 * (size_t)n * n * n;
    m->V = (double *)malloc(3 * nv * sizeof(double));
    m->T = (uint32_t *)malloc(4 * m->nt * sizeof(uint32_t));
    for (k = 0; k <= n; k++)
        for (j = 0; j <= n; j++)
            for (i = 0; i <= n; i++) {
                size_t v = ((size_t)k * (n + 1) + j) * (n + 1) + i;
                int idx[3] = {i, j, k};
                for (a = 0; a < 3; a++) {
                    double x = (double)idx[a] / n;
                    if (jitter > 0 && idx[0] > 0 && idx[0] < n && idx[1] > 0 && idx[1] < n &&
                        idx[2] > 0 && idx[2] < n)
                        x += jitter * (2 * rnd() - 1) / n;
                    m->V[3 * v + (size_t)a] = x;
                }
            }
    for (k = 0; k < n; k++)
        for (j = 0; j < n; j++)
            for (i = 0; i < n; i++)
                for (s = 0; s < 6; s++) {
                    int c[3] = {i, j, k}, q;
                    uint32_t *T = m->T + 4 * t++;
                    for (q = 0; q < 4; q++) {
                        if (q > 0)
                            c[perm[s][q - 1]]++;
                        T[q] = (uint32_t)(((size_t)c[2] * (n + 1) + c[1]) * (n + 1) + c[0]);
                    }
                    if (orient(m->V + 3 * T[0], m->V + 3 * T[1], m->V + 3 * T[2], m->V + 3 * T[3]) < 0) {
                        uint32_t x = T[2];
                        T[2] = T[3];
                        T[3] = x;
                    }
                }
}

static void free_mesh(svam_tetmesh *m)
{
    free(m->V);
    free(m->T);
    memset(m, 0, sizeof *m);
}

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

static double mesh_volume(const svam_mesh *s)
{
    long double vol = 0;
    size_t t;
    for (t = 0; t < s->nt; t++) {
        const double *a = s->V + 3 * s->T[3 * t], *b = s->V + 3 * s->T[3 * t + 1];
        const double *c = s->V + 3 * s->T[3 * t + 2];
        double o[3] = {0.5, 0.5, 0.5};
        vol += orient(o, a, b, c) / 6.0;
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
                fprintf(stderr, "triangle %zu degenerate\n", i);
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
    if (svam_mesh_diagnose(&ctx, s, NULL, &rep) != SVAM_OK)
        return -1;
    if (strict && !svam_mesh_report_is_solid(&rep))
        return -2;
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
        CHECK_REL(mv, r->volume[k], tol);
        if (r->volume[k] > 0)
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

static void opts(svam_layers_options *o, int n, double f, const uint8_t *dom)
{
    svam_layers_options_init(o);
    o->layers = n;
    o->fill = f;
    o->tet_in_domain = dom;
}

/* ---- Tests ------------------------------------------------------------------------ */

TEST(layers_fraction_formula_matches_truncated_powers)
{
    int it;
    rng_state = 1;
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
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i, j;
    test_ctx_init(&ctx, &ta);
    rng_state = 7;
    grid_mesh(&m, 7, 0.2);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = m.V[3 * i];
    opts(&o, 5, 0.5, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    CHECK(r.nlevels == 4 && r.nbands == 5);
    for (j = 0; j < r.nbands; j++)
        CHECK_NEAR(r.band_volume[j], 0.2, 1e-12);
    CHECK_NEAR(r.volume[0], 0.6, 1e-12);
    CHECK_NEAR(r.volume[1], 0.4, 1e-12);
    check_result(&m, u, NULL, &r, 0, 1);
    svam_layers_result_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_fill_03_gives_material1_fraction_03)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i;
    test_ctx_init(&ctx, &ta);
    rng_state = 8;
    grid_mesh(&m, 6, 0.25);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++) /* slabs along z, plus a generic (random) field check */
        u[i] = m.V[3 * i + 2];
    opts(&o, 4, 0.3, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    CHECK(r.nlevels == 3);
    CHECK_NEAR(r.volume[0], 0.3, 1e-12);
    CHECK_NEAR(r.band_volume[0], 0.15, 1e-12);
    CHECK_NEAR(r.band_volume[1], 0.35, 1e-12);
    check_result(&m, u, NULL, &r, 0, 1);
    svam_layers_result_free(&ctx, &r);
    for (i = 0; i < m.nv; i++)
        u[i] = rnd();
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    {
        long double band[8];
        double v1 = 0;
        formula_bands(&m, u, NULL, r.levels, r.nlevels, band);
        for (i = 0; i < r.nbands; i += 2)
            v1 += (double)band[i];
        CHECK_NEAR(r.volume[0], v1, 1e-9);
    }
    check_result(&m, u, NULL, &r, 1, 1);
    svam_layers_result_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_distance_field_gives_closed_spherical_shells)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i;
    test_ctx_init(&ctx, &ta);
    rng_state = 9;
    grid_mesh(&m, 10, 0.2);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++) {
        double dx = m.V[3 * i] - 0.4321, dy = m.V[3 * i + 1] - 0.5234, dz = m.V[3 * i + 2] - 0.4711;
        u[i] = sqrt(dx * dx + dy * dy + dz * dz);
    }
    opts(&o, 6, 0.5, NULL);
    o.u_max = 0.9; /* inner shells inside the cube, the outer ones clipped by it */
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    CHECK(r.nlevels == 5);
    CHECK(r.material[0].nt > 0 && r.material[1].nt > 0);
    check_result(&m, u, NULL, &r, 1, 1);
    /* the ball of the first two bands (radius 0.3) is about 4/3 π r³ (P1 interpolation
     * of a convex function overestimates it, so the ball is slightly smaller) */
    CHECK_REL(r.band_volume[0] + r.band_volume[1], 4.0 / 3.0 * 3.14159265358979 * 0.027, 0.1);
    svam_layers_result_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_random_field_matches_formula_and_closes)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i;
    int n;
    test_ctx_init(&ctx, &ta);
    rng_state = 10;
    grid_mesh(&m, 6, 0.25);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = rnd();
    for (n = 1; n <= 7; n += 3) {
        opts(&o, n, n == 7 ? 0.35 : 0.5, NULL);
        CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
        check_result(&m, u, NULL, &r, 1, 0);
        if (n == 1)
            CHECK(r.material[1].nt == 0 && r.nbands == 1);
        svam_layers_result_free(&ctx, &r);
    }
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_cube_minus_inner_cube_domain_is_closed_and_exact)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    uint8_t *dom;
    size_t i;
    test_ctx_init(&ctx, &ta);
    rng_state = 11;
    grid_mesh(&m, 8, 0.0);
    dom = hole_domain(8, 2, 6);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++) {
        double dx = m.V[3 * i] - 0.5, dy = m.V[3 * i + 1] - 0.5, dz = m.V[3 * i + 2] - 0.5;
        u[i] = sqrt(dx * dx + dy * dy + dz * dz) + 1e-3 * rnd();
    }
    opts(&o, 5, 0.5, dom);
    o.u_min = 0.2;
    o.u_max = 0.8;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    CHECK_NEAR(r.domain_volume, 1.0 - 0.125, 1e-12);
    check_result(&m, u, dom, &r, 1, 0);
    svam_layers_result_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
    free(dom);
    free(u);
    free_mesh(&m);
}

TEST(layers_levels_through_vertices_still_give_valid_solids)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i;
    int it;
    test_ctx_init(&ctx, &ta);
    rng_state = 12;
    grid_mesh(&m, 6, 0.0);
    u = (double *)malloc(m.nv * sizeof *u);
    for (it = 0; it < 4; it++) {
        for (i = 0; i < m.nv; i++) {
            if (it == 0) /* integer planes: every level lies on grid planes */
                u[i] = (double)(i % 7) / 6.0;
            else if (it == 1) /* diagonal planes through vertices */
                u[i] = (double)((i % 7) + (i / 7) % 7 + i / 49) / 18.0;
            else /* random integer values: saddles, touching layers, flat tets */
                u[i] = (double)(int)(rnd() * 7) / 6.0;
        }
        opts(&o, 3, 0.5, NULL);
        if (it == 3)
            o.layers = 6;
        CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
        check_result(&m, u, NULL, &r, 0, 0);
        if (it == 0) {
            CHECK_NEAR(r.band_volume[0], 1.0 / 3.0, 1e-12);
        }
        svam_layers_result_free(&ctx, &r);
    }
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_random_ties_over_many_seeds_stay_closed_and_manifold)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    uint8_t *dom;
    size_t i, t;
    int seed;
    test_ctx_init(&ctx, &ta);
    for (seed = 0; seed < 40; seed++) {
        int n = 3 + seed % 4, vals = 2 + seed % 5;
        rng_state = 1000 + (uint64_t)seed;
        grid_mesh(&m, n, seed % 2 ? 0.2 : 0.0);
        u = (double *)malloc(m.nv * sizeof *u);
        dom = (uint8_t *)malloc(m.nt);
        for (i = 0; i < m.nv; i++) /* values on the levels of N = vals − 1... */
            u[i] = (double)(int)(rnd() * vals) / (vals - 1 > 0 ? vals - 1 : 1);
        for (t = 0; t < m.nt; t++) /* ... and a ragged domain */
            dom[t] = seed % 3 == 0 ? 1 : rnd() < 0.8;
        opts(&o, vals - 1 > 0 ? vals - 1 : 1, 0.5, dom);
        CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
        check_result(&m, u, dom, &r, 0, seed % 4 ? -1 : 0);
        svam_layers_result_free(&ctx, &r);
        free(u);
        free(dom);
        free_mesh(&m);
    }
    CHECK_NO_LEAKS(&ta);
}

TEST(layers_domain_touching_along_edge_and_vertex_is_split_per_shell)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    uint8_t *dom;
    size_t i, t;
    int n = 4;
    test_ctx_init(&ctx, &ta);
    grid_mesh(&m, n, 0.0);
    dom = (uint8_t *)calloc(m.nt, 1);
    /* cell (1,1,1) touches (2,2,1) along an edge, (0,0,0) and (2,0,2) at a vertex */
    for (t = 0; t < m.nt; t++) {
        size_t c = t / 6;
        int i0 = (int)(c % n), j0 = (int)(c / n % n), k0 = (int)(c / n / n);
        dom[t] = (i0 == 1 && j0 == 1 && k0 == 1) || (i0 == 2 && j0 == 2 && k0 == 1) ||
                 (i0 == 2 && j0 == 0 && k0 == 2) || (i0 == 0 && j0 == 0 && k0 == 0);
    }
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = 0.3 * m.V[3 * i] + 0.2 * m.V[3 * i + 1] + 0.45 * m.V[3 * i + 2] + 0.01;
    opts(&o, 1, 0.5, dom);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    CHECK_NEAR(r.volume[0], 4.0 / 64.0, 1e-12);
    CHECK(r.material[0].nt == 4 * 12);
    CHECK(r.material[0].nv == 4 * 8);
    check_result(&m, u, dom, &r, 0, 0);
    svam_layers_result_free(&ctx, &r);
    opts(&o, 4, 0.5, dom);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    check_result(&m, u, dom, &r, 1, 0);
    svam_layers_result_free(&ctx, &r);
    CHECK_NO_LEAKS(&ta);
    free(dom);
    free(u);
    free_mesh(&m);
}

TEST(layers_odd_layer_count_ends_with_a_half_period)
{
    svam_ctx ctx;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i;
    svam_ctx_init(&ctx);
    grid_mesh(&m, 5, 0.0);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = m.V[3 * i + 1] * 0.999 + 0.0003;
    opts(&o, 3, 0.25, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    /* levels 2f/3, 2/3, (2+2f)/3: the last half period is split too */
    CHECK(r.nlevels == 3);
    CHECK_NEAR(r.levels[0], 0.5 / 3, 1e-15);
    CHECK_NEAR(r.levels[1], 2.0 / 3, 1e-15);
    CHECK_NEAR(r.levels[2], 2.5 / 3, 1e-15);
    svam_layers_result_free(&ctx, &r);
    opts(&o, 3, 0.75, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_OK);
    CHECK(r.nlevels == 2); /* (2+1.5)/3 > 1: the last band is all material 1 */
    CHECK_NEAR(r.volume[0], (0.5 - 0.0003) / 0.999 + (1 - (2.0 / 3 - 0.0003) / 0.999), 1e-12);
    check_result(&m, u, NULL, &r, 0, 1);
    svam_layers_result_free(&ctx, &r);
    free(u);
    free_mesh(&m);
}

TEST(layers_isosurface_of_linear_field_is_a_flat_open_square)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_mesh s;
    double *u, area = 0;
    size_t i;
    test_ctx_init(&ctx, &ta);
    rng_state = 13;
    grid_mesh(&m, 5, 0.2);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = m.V[3 * i];
    CHECK_STATUS(svam_layers_isosurface(&ctx, &m, u, 0.37, NULL, &s), SVAM_OK);
    CHECK(s.nt > 0);
    for (i = 0; i < s.nt; i++) {
        const double *a = s.V + 3 * s.T[3 * i], *b = s.V + 3 * s.T[3 * i + 1];
        const double *c = s.V + 3 * s.T[3 * i + 2];
        /* x-component of the normal: positive (towards increasing u) */
        double nx = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
        CHECK(nx > 0);
        area += nx / 2;
        CHECK_NEAR(a[0], 0.37, 1e-12);
    }
    CHECK_NEAR(area, 1.0, 1e-12);
    svam_mesh_free(&ctx, &s);
    /* a level through vertices: the surface still has the full area, once */
    CHECK_STATUS(svam_layers_isosurface(&ctx, &m, u, 0.0, NULL, &s), SVAM_OK);
    area = 0;
    for (i = 0; i < s.nt; i++) {
        const double *a = s.V + 3 * s.T[3 * i], *b = s.V + 3 * s.T[3 * i + 1];
        const double *c = s.V + 3 * s.T[3 * i + 2];
        area += ((b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1])) / 2;
    }
    CHECK(s.nt == 0 || fabs(area) < 1e-12 || fabs(area - 1.0) < 1e-12);
    svam_mesh_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_neighbors_are_symmetric_and_boundary_count_is_right)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    uint32_t *nb;
    size_t t, nbound = 0;
    int i, j;
    test_ctx_init(&ctx, &ta);
    grid_mesh(&m, 4, 0.0);
    CHECK_STATUS(svam_layers_tet_neighbors(&ctx, &m, &nb), SVAM_OK);
    for (t = 0; t < m.nt; t++)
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
    svam_layers_neighbors_free(&ctx, nb);
    m.T[4 * 5 + 1] = m.T[4 * 5];
    CHECK_STATUS(svam_layers_tet_neighbors(&ctx, &m, &nb), SVAM_E_BAD_MESH);
    CHECK(nb == NULL);
    CHECK_NO_LEAKS(&ta);
    free_mesh(&m);
}

TEST(layers_rejects_bad_options_and_input)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    double *u;
    size_t i;
    test_ctx_init(&ctx, &ta);
    grid_mesh(&m, 2, 0.0);
    u = (double *)calloc(m.nv, sizeof *u);
    opts(&o, 0, 0.5, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "layers") != NULL);
    opts(&o, 3, 1.0, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_E_INVALID_ARG);
    opts(&o, 3, 0.5, NULL);
    o.u_max = o.u_min;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_E_INVALID_ARG);
    opts(&o, 3, 0.5, NULL);
    o.struct_size = 3;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_E_INVALID_ARG);
    u[3] = NAN;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, NULL, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "vertex 3") != NULL);
    u[3] = 0;
    m.T[7] = (uint32_t)m.nv;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, NULL, &r), SVAM_E_INVALID_ARG);
    CHECK(strstr(ctx.message, "tet 1") != NULL);
    for (i = 0; i < sizeof r; i++)
        CHECK(((unsigned char *)&r)[i] == 0);
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

static int cancel_now(void *user, const char *stage, double fraction)
{
    (void)fraction;
    ++*(int *)user;
    return strcmp(stage, "layers") == 0;
}

TEST(layers_empty_mesh_and_cancellation)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m, e;
    svam_layers_options o;
    svam_layers_result r;
    double *u, dummy = 0;
    size_t i;
    int calls = 0;
    test_ctx_init(&ctx, &ta);
    memset(&e, 0, sizeof e);
    opts(&o, 4, 0.5, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &e, &dummy, &o, &r), SVAM_OK);
    CHECK(r.material[0].nt == 0 && r.material[1].nt == 0 && r.volume[0] == 0 && r.nbands == 4);
    svam_layers_result_free(&ctx, &r);
    grid_mesh(&m, 3, 0.0);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = m.V[3 * i];
    ctx.progress = cancel_now;
    ctx.progress_user = &calls;
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &r), SVAM_E_CANCELLED);
    CHECK(calls == 1 && r.material[0].V == NULL && r.levels == NULL);
    CHECK_NO_LEAKS(&ta);
    free(u);
    free_mesh(&m);
}

TEST(layers_output_is_deterministic)
{
    svam_ctx ctx;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result a, b;
    double *u;
    size_t i;
    int k;
    svam_ctx_init(&ctx);
    rng_state = 14;
    grid_mesh(&m, 5, 0.2);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = (double)(int)(rnd() * 5) / 4.0;
    opts(&o, 4, 0.5, NULL);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &a), SVAM_OK);
    CHECK_STATUS(svam_layers_build(&ctx, &m, u, &o, &b), SVAM_OK);
    for (k = 0; k < 2; k++) {
        CHECK(a.material[k].nv == b.material[k].nv && a.material[k].nt == b.material[k].nt);
        CHECK(memcmp(a.material[k].V, b.material[k].V, 3 * a.material[k].nv * sizeof(double)) == 0);
        CHECK(memcmp(a.material[k].T, b.material[k].T, 3 * a.material[k].nt * sizeof(uint32_t)) == 0);
    }
    svam_layers_result_free(&ctx, &a);
    svam_layers_result_free(&ctx, &b);
    free(u);
    free_mesh(&m);
}

TEST(layers_allocation_failure_at_every_step_leaks_nothing)
{
    svam_ctx ctx;
    test_alloc ta;
    svam_tetmesh m;
    svam_layers_options o;
    svam_layers_result r;
    svam_mesh s;
    double *u;
    size_t i;
    long k, ok_at = 0;
    rng_state = 15;
    grid_mesh(&m, 3, 0.2);
    u = (double *)malloc(m.nv * sizeof *u);
    for (i = 0; i < m.nv; i++)
        u[i] = (double)(int)(rnd() * 5) / 4.0;
    opts(&o, 4, 0.5, NULL);
    for (k = 1; k < 100000 && !ok_at; k++) {
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_layers_build(&ctx, &m, u, &o, &r);
        if (st == SVAM_OK) {
            ok_at = k;
            svam_layers_result_free(&ctx, &r);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
            CHECK(r.material[0].T == NULL && r.band_volume == NULL);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(ok_at > 5);
    for (k = 1, ok_at = 0; k < 100000 && !ok_at; k++) {
        svam_status st;
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        st = svam_layers_isosurface(&ctx, &m, u, 0.5, NULL, &s);
        if (st == SVAM_OK) {
            ok_at = k;
            svam_mesh_free(&ctx, &s);
        } else {
            CHECK_STATUS(st, SVAM_E_NOMEM);
        }
        CHECK_NO_LEAKS(&ta);
    }
    CHECK(ok_at > 2);
    free(u);
    free_mesh(&m);
}

static const test_case cases[] = {
    T(layers_fraction_formula_matches_truncated_powers),
    T(layers_linear_field_gives_slabs_with_analytic_volumes),
    T(layers_fill_03_gives_material1_fraction_03),
    T(layers_distance_field_gives_closed_spherical_shells),
    T(layers_random_field_matches_formula_and_closes),
    T(layers_cube_minus_inner_cube_domain_is_closed_and_exact),
    T(layers_levels_through_vertices_still_give_valid_solids),
    T(layers_random_ties_over_many_seeds_stay_closed_and_manifold),
    T(layers_domain_touching_along_edge_and_vertex_is_split_per_shell),
    T(layers_odd_layer_count_ends_with_a_half_period),
    T(layers_isosurface_of_linear_field_is_a_flat_open_square),
    T(layers_neighbors_are_symmetric_and_boundary_count_is_right),
    T(layers_rejects_bad_options_and_input),
    T(layers_empty_mesh_and_cancellation),
    T(layers_output_is_deterministic),
    T(layers_allocation_failure_at_every_step_leaks_nothing),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
