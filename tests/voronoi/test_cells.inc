/* tests/voronoi/test_cells.inc — Voronoi cell cases (included by test_voronoi.c): each
 * cell closed, outward and manifold, the cells partition the box, each contains its
 * component (winding number of every component vertex) and no other. */
#include "geom/internal.h"

static void box_mesh(double x0, double y0, double z0, double sx, double sy, double sz,
                     svam_mesh *m)
{
    static const uint32_t F[36] = {0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4,
                                   2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5};
    int i;
    m->nv = 8;
    m->nt = 12;
    m->V = malloc(24 * sizeof *m->V);
    m->T = malloc(36 * sizeof *m->T);
    for (i = 0; i < 8; i++) {
        m->V[3 * i] = x0 + (i & 1) * sx;
        m->V[3 * i + 1] = y0 + ((i >> 1) & 1) * sy;
        m->V[3 * i + 2] = z0 + ((i >> 2) & 1) * sz;
    }
    memcpy(m->T, F, sizeof F);
}

static void sphere_mesh(double cx, double cy, double cz, double r, size_t s, svam_mesh *m)
{
    size_t rings = s, segs = s, i, j, c = 0;
    m->nv = (rings - 1) * segs + 2;
    m->V = malloc(3 * m->nv * sizeof *m->V);
    m->T = malloc(3 * 2 * segs * rings * sizeof *m->T);
    m->V[0] = cx; m->V[1] = cy; m->V[2] = cz + r;
    for (i = 1; i < rings; i++)
        for (j = 0; j < segs; j++) {
            double th = 3.14159265358979 * (double)i / (double)rings;
            double ph = 2 * 3.14159265358979 * (double)j / (double)segs;
            double *p = m->V + 3 * (1 + (i - 1) * segs + j);
            p[0] = cx + r * sin(th) * cos(ph);
            p[1] = cy + r * sin(th) * sin(ph);
            p[2] = cz + r * cos(th);
        }
    m->V[3 * (m->nv - 1)] = cx;
    m->V[3 * (m->nv - 1) + 1] = cy;
    m->V[3 * (m->nv - 1) + 2] = cz - r;
    for (j = 0; j < segs; j++) {
        m->T[c++] = 0;
        m->T[c++] = (uint32_t)(1 + j);
        m->T[c++] = (uint32_t)(1 + (j + 1) % segs);
    }
    for (i = 1; i + 1 < rings; i++)
        for (j = 0; j < segs; j++) {
            uint32_t a = (uint32_t)(1 + (i - 1) * segs + j);
            uint32_t b = (uint32_t)(1 + (i - 1) * segs + (j + 1) % segs);
            m->T[c++] = a; m->T[c++] = (uint32_t)(a + segs); m->T[c++] = (uint32_t)(b + segs);
            m->T[c++] = a; m->T[c++] = (uint32_t)(b + segs); m->T[c++] = b;
        }
    for (j = 0; j < segs; j++) {
        uint32_t a = (uint32_t)(1 + (rings - 2) * segs + j);
        uint32_t b = (uint32_t)(1 + (rings - 2) * segs + (j + 1) % segs);
        m->T[c++] = (uint32_t)(m->nv - 1); m->T[c++] = b; m->T[c++] = a;
    }
    m->nt = c / 3;
}

static void free_meshes(svam_mesh *m, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        free(m[i].V);
        free(m[i].T);
    }
}

/* Winding number of p w.r.t. the closed mesh m (Van Oosterom & Strackee solid angles). */
static double winding(const svam_mesh *m, const double *p)
{
    double w = 0;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        double a[3], b[3], c[3], la, lb, lc, det, den;
        int k;
        for (k = 0; k < 3; k++) {
            a[k] = m->V[3 * m->T[3 * t] + k] - p[k];
            b[k] = m->V[3 * m->T[3 * t + 1] + k] - p[k];
            c[k] = m->V[3 * m->T[3 * t + 2] + k] - p[k];
        }
        la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
              a[2] * (b[0] * c[1] - b[1] * c[0]);
        den = la * lb * lc + (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * lc +
              (b[0] * c[0] + b[1] * c[1] + b[2] * c[2]) * la +
              (c[0] * a[0] + c[1] * a[1] + c[2] * a[2]) * lb;
        w += 2 * atan2(det, den);
    }
    return w / (4 * 3.14159265358979323846);
}

/* Closed, oriented 2-manifold with edges: every edge used exactly once in each
 * direction; no repeated vertex; no exactly collinear triangle. Returns the volume. */
static double check_closed(const svam_mesh *m)
{
    size_t n = 3 * m->nt, i, bad = 0, degen = 0;
    uint64_t *k = malloc(n * sizeof *k + 8);
    double vol = 0;
    for (i = 0; i < m->nt; i++) {
        const uint32_t *t = m->T + 3 * i;
        const double *a = m->V + 3 * t[0], *b = m->V + 3 * t[1], *c = m->V + 3 * t[2];
        int j;
        for (j = 0; j < 3; j++)
            k[3 * i + j] = (uint64_t)t[j] << 32 | t[(j + 1) % 3];
        if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || svam__collinear3(a, b, c))
            degen++;
        vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0;
    }
    qsort(k, n, sizeof *k, cmp_u64);
    for (i = 0; i < n; i++) {
        uint64_t rev = (k[i] << 32) | (k[i] >> 32);
        if ((i + 1 < n && k[i + 1] == k[i]) || !bsearch(&rev, k, n, sizeof *k, cmp_u64))
            bad++;
    }
    CHECK_MSG(bad == 0, "%zu edges not matched by exactly one reversed edge", bad);
    CHECK_MSG(degen == 0, "%zu degenerate triangles", degen);
    free(k);
    return vol;
}

static void check_cells(const svam_cells *cells, const svam_mesh *comp, size_t ncomp)
{
    svam_ctx ctx;
    double boxv = 1, sum = 0;
    size_t c, i, j;
    int a;
    svam_ctx_init(&ctx);
    CHECK(cells->ncomp == ncomp);
    for (a = 0; a < 3; a++)
        boxv *= cells->box[a + 3] - cells->box[a];
    for (c = 0; c < ncomp; c++) {
        svam_mesh m;
        double vol;
        CHECK_STATUS(svam_cells_extract(&ctx, cells, c, &m), SVAM_OK);
        vol = check_closed(&m);
        {
            /* independent oracle: the mesh module's exact diagnosis, self-intersections
             * included */
            svam_mesh_report r;
            char why[256];
            CHECK_STATUS(svam_mesh_diagnose(&ctx, &m, NULL, &r), SVAM_OK);
            svam_mesh_report_describe(&r, why, sizeof why);
            CHECK_MSG(svam_mesh_report_is_solid(&r), "cell %zu: %s", c, why);
        }
        CHECK_NEAR(vol, cells->cell_volume[c], 1e-9 * boxv);
        CHECK(vol > 0);
        sum += vol;
        for (i = 0; i < m.nv; i++)
            for (a = 0; a < 3; a++) {
                CHECK(m.V[3 * i + a] >= cells->box[a]);
                CHECK(m.V[3 * i + a] <= cells->box[a + 3]);
            }
        /* every vertex of component j is inside cell c iff j == c */
        for (j = 0; j < ncomp; j++) {
            size_t bad = 0;
            for (i = 0; i < comp[j].nv; i++) {
                double w = winding(&m, comp[j].V + 3 * i);
                if (fabs(w - (j == c ? 1.0 : 0.0)) > 1e-6)
                    bad++;
            }
            CHECK_MSG(bad == 0, "%zu vertices of component %zu wrongly placed w.r.t. cell %zu",
                      bad, j, c);
        }
        svam_mesh_free(&ctx, &m);
    }
    CHECK_NEAR(sum, boxv, 1e-9 * boxv);
    /* interface triangles: labels differ, the front side is a cell or the outside */
    for (i = 0; i < cells->nt; i++) {
        CHECK(cells->label[2 * i] >= 0 && cells->label[2 * i] < (int32_t)ncomp);
        CHECK(cells->label[2 * i + 1] != cells->label[2 * i]);
        CHECK(cells->label[2 * i + 1] >= -1 && cells->label[2 * i + 1] < (int32_t)ncomp);
    }
}

TEST(cells_two_boxes_partition_the_box)
{
    svam_mesh comp[2];
    svam_cells cells;
    svam_ctx ctx;
    test_alloc ta;
    test_ctx_init(&ctx, &ta);
    box_mesh(0, 0, 0, 1, 1, 1, &comp[0]);
    box_mesh(2.5, 0.25, 0.5, 1, 2, 0.5, &comp[1]);
    CHECK_MSG(svam_voronoi_cells(&ctx, comp, 2, NULL, &cells) == SVAM_OK, "%s", ctx.message);
    if (cells.nt)
        check_cells(&cells, comp, 2);
    svam_cells_free(&ctx, &cells);
    CHECK_NO_LEAKS(&ta);
    free_meshes(comp, 2);
}

TEST(cells_lattice_aligned_boxes_are_closed_without_degenerate_triangles)
{
    /* integer coordinates and spacing: the sites are a lattice, every Voronoi vertex is
     * shared by many co-spherical Delaunay tets */
    svam_mesh comp[3];
    svam_cells cells;
    svam_cells_options o;
    svam_ctx ctx;
    test_alloc ta;
    test_ctx_init(&ctx, &ta);
    box_mesh(0, 0, 0, 2, 2, 2, &comp[0]);
    box_mesh(4, 0, 0, 2, 2, 2, &comp[1]);
    box_mesh(0, 4, 0, 2, 2, 2, &comp[2]);
    svam_cells_options_init(&o);
    o.spacing = 0.5;
    CHECK_MSG(svam_voronoi_cells(&ctx, comp, 3, &o, &cells) == SVAM_OK, "%s", ctx.message);
    if (cells.nt)
        check_cells(&cells, comp, 3);
    svam_cells_free(&ctx, &cells);
    CHECK_NO_LEAKS(&ta);
    free_meshes(comp, 3);
}

TEST(cells_six_spheres_and_boxes_partition_the_box)
{
    svam_mesh comp[6];
    svam_cells cells;
    svam_cells_options o;
    svam_ctx ctx;
    test_alloc ta;
    int i;
    test_ctx_init(&ctx, &ta);
    for (i = 0; i < 3; i++)
        sphere_mesh(3.0 * i, 0, 0.2 * i, 1.0, 12, &comp[i]);
    for (i = 0; i < 3; i++)
        box_mesh(3.0 * i - 0.8, 2.5, 0.1 * i, 1.6, 1.0 + 0.3 * i, 1.2, &comp[3 + i]);
    svam_cells_options_init(&o);
    o.spacing = 0.3;
    CHECK_MSG(svam_voronoi_cells(&ctx, comp, 6, &o, &cells) == SVAM_OK, "%s", ctx.message);
    if (cells.nt)
        check_cells(&cells, comp, 6);
    svam_cells_free(&ctx, &cells);
    CHECK_NO_LEAKS(&ta);
    free_meshes(comp, 6);
}

TEST(cells_single_component_fills_the_box)
{
    svam_mesh comp[1];
    svam_cells cells;
    svam_cells_options o;
    svam_ctx ctx;
    test_alloc ta;
    test_ctx_init(&ctx, &ta);
    sphere_mesh(0, 0, 0, 1.0, 10, &comp[0]);
    svam_cells_options_init(&o);
    o.has_extra_bbox = 1;
    o.extra_bbox[0] = -30; o.extra_bbox[1] = -1; o.extra_bbox[2] = -1;
    o.extra_bbox[3] = 1; o.extra_bbox[4] = 1; o.extra_bbox[5] = 1;
    CHECK_MSG(svam_voronoi_cells(&ctx, comp, 1, &o, &cells) == SVAM_OK, "%s", ctx.message);
    CHECK(cells.box[0] < -30);
    if (cells.nt)
        check_cells(&cells, comp, 1);
    svam_cells_free(&ctx, &cells);
    CHECK_NO_LEAKS(&ta);
    free_meshes(comp, 1);
}

TEST(cells_reject_overlapping_and_too_close_components)
{
    svam_mesh comp[2];
    svam_cells cells;
    svam_cells_options o;
    svam_ctx ctx;
    test_alloc ta;
    test_ctx_init(&ctx, &ta);
    box_mesh(0, 0, 0, 1, 1, 1, &comp[0]);
    box_mesh(0.5, 0.5, 0.5, 1, 1, 1, &comp[1]);
    CHECK_STATUS(svam_voronoi_cells(&ctx, comp, 2, NULL, &cells), SVAM_E_GEOMETRY);
    CHECK(strstr(ctx.message, "components 1 and 2") != NULL);
    CHECK(cells.T == NULL && cells.nt == 0);
    free_meshes(comp + 1, 1);
    /* 0.05 apart with a coarse fixed spacing: the bisector cannot separate them */
    box_mesh(1.05, 0.3, 0.2, 1, 1, 1, &comp[1]);
    svam_cells_options_init(&o);
    o.spacing = 0.5;
    CHECK_STATUS(svam_voronoi_cells(&ctx, comp, 2, &o, &cells), SVAM_E_GEOMETRY);
    CHECK(strstr(ctx.message, "components 1 and 2") != NULL);
    CHECK(strstr(ctx.message, "too close") != NULL);
    /* automatic spacing adapts to the gap */
    free_meshes(comp + 1, 1);
    box_mesh(1.2, 0.3, 0.2, 1, 1, 1, &comp[1]);
    CHECK_MSG(svam_voronoi_cells(&ctx, comp, 2, NULL, &cells) == SVAM_OK, "%s", ctx.message);
    if (cells.nt)
        check_cells(&cells, comp, 2);
    svam_cells_free(&ctx, &cells);
    CHECK_NO_LEAKS(&ta);
    free_meshes(comp, 2);
}

/* Two 5x5x2 boxes face to face 0.3 and 0.01 apart, automatic spacing: the narrow gap is
 * sampled by mirrored samples, not by a spacing of a third of the gap (which needed
 * about 4.5e7 sites at 0.01), so the narrower gap takes no finer spacing and about as
 * many sites, and
 * the wall between the facing faces lies near the gap's mid-plane. */
TEST(cells_narrow_gap_costs_no_more_sites_and_its_wall_is_on_the_mid_plane)
{
    static const double gaps[2] = {0.3, 0.01};
    svam_mesh comp[2];
    svam_cells cells;
    svam_ctx ctx;
    test_alloc ta;
    size_t sites[2] = {0, 0}, i, in_gap;
    double spacing[2] = {0, 0};
    int g, k;
    test_ctx_init(&ctx, &ta);
    for (g = 0; g < 2; g++) {
        double mid = 5.0 + 0.5 * gaps[g], worst = 0;
        box_mesh(0, 0, 0, 5, 5, 2, &comp[0]);
        box_mesh(5.0 + gaps[g], 0, 0, 5, 5, 2, &comp[1]);
        CHECK_MSG(svam_voronoi_cells(&ctx, comp, 2, NULL, &cells) == SVAM_OK, "gap %g: %s",
                  gaps[g], ctx.message);
        if (cells.nt)
            check_cells(&cells, comp, 2);
        sites[g] = cells.nsites, spacing[g] = cells.spacing;
        in_gap = 0;
        for (i = 0; i < cells.nt; i++) {
            int inside = cells.label[2 * i + 1] >= 0;
            for (k = 0; k < 3 && inside; k++) {
                const double *v = cells.V + 3 * (size_t)cells.T[3 * i + k];
                inside = v[0] > 4.99 && v[0] < 5.01 + gaps[g] && v[1] > 0 && v[1] < 5 &&
                         v[2] > 0 && v[2] < 2;
            }
            if (!inside)
                continue;
            in_gap++;
            for (k = 0; k < 3; k++) {
                double d = fabs(cells.V[3 * (size_t)cells.T[3 * i + k]] - mid);
                worst = d > worst ? d : worst;
            }
        }
        CHECK_MSG(in_gap > 0, "gap %g: no wall triangle between the faces", gaps[g]);
        CHECK_MSG(worst < 0.25 * gaps[g], "gap %g: the wall strays %g from the mid-plane",
                  gaps[g], worst);
        svam_cells_free(&ctx, &cells);
        free_meshes(comp, 2);
    }
    CHECK_MSG(spacing[1] >= 0.999 * spacing[0], "spacing %g at 0.01, %g at 0.3", spacing[1], spacing[0]);
    CHECK_MSG((double)sites[1] < 1.5 * (double)sites[0], "%lu sites at 0.01, %lu at 0.3",
              (unsigned long)sites[1], (unsigned long)sites[0]);
    CHECK_NO_LEAKS(&ta);
}

TEST(cells_allocation_failures_leak_nothing)
{
    svam_mesh comp[2];
    svam_cells cells;
    svam_cells_options o;
    svam_ctx ctx;
    test_alloc ta;
    long k, total;
    box_mesh(0, 0, 0, 1, 1, 1, &comp[0]);
    box_mesh(2, 0, 0, 1, 1, 1, &comp[1]);
    svam_cells_options_init(&o);
    o.spacing = 1.0;
    test_ctx_init(&ctx, &ta);
    CHECK_MSG(svam_voronoi_cells(&ctx, comp, 2, &o, &cells) == SVAM_OK, "%s", ctx.message);
    svam_cells_free(&ctx, &cells);
    total = ta.total_allocs;
    for (k = 1; k <= total; k++) {
        test_ctx_init(&ctx, &ta);
        ta.fail_at = k;
        CHECK_STATUS(svam_voronoi_cells(&ctx, comp, 2, &o, &cells), SVAM_E_NOMEM);
        CHECK(cells.T == NULL && cells.V == NULL);
        CHECK_NO_LEAKS(&ta);
    }
    free_meshes(comp, 2);
}

#define CELL_CASES \
    T(cells_two_boxes_partition_the_box), \
    T(cells_lattice_aligned_boxes_are_closed_without_degenerate_triangles), \
    T(cells_six_spheres_and_boxes_partition_the_box), \
    T(cells_single_component_fills_the_box), \
    T(cells_reject_overlapping_and_too_close_components), \
    T(cells_narrow_gap_costs_no_more_sites_and_its_wall_is_on_the_mid_plane), \
    T(cells_allocation_failures_leak_nothing)
