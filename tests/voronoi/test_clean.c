/* tests/voronoi/test_clean.c — svam_cells_clean: after collapsing the short edges of the
 * interface complex every cell is still a closed, outward, embedded 2-manifold, the cells
 * still partition the box, contain their components and meet none; short edges are gone
 * except refused ones; failures leave the cells unchanged; the result is deterministic. */
#include "harness.h"
#include "svam/voronoi.h"
#include "svam/predicates.h"
#include "svam/mesh.h"
#include "svam/svam.h"
#include "geom/internal.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAXC 16

typedef struct scene {
    svam_mesh comp[MAXC];
    size_t n;
    svam_cells cells;
} scene;

static void scene_free(svam_ctx *ctx, scene *s)
{
    size_t c;
    for (c = 0; c < s->n; c++)
        svam_mesh_free(ctx, s->comp + c);
    svam_cells_free(ctx, &s->cells);
    memset(s, 0, sizeof *s);
}

static svam_placement at(double x, double y, double z, double rz)
{
    svam_placement p;
    memset(&p, 0, sizeof p);
    p.translate[0] = x, p.translate[1] = y, p.translate[2] = z;
    p.rotate_deg[2] = rz;
    return p;
}

/* Two boxes, a sphere and a cylinder; spacing h (0 = automatic). */
static int mixed_scene(svam_ctx *ctx, double h, scene *s)
{
    double sz[3] = {1.0, 0.6, 0.4}, sz2[3] = {0.5, 0.5, 1.2};
    svam_placement p0 = at(0, 0, 0, 0), p1 = at(2.1, 0.3, 0.1, 17), p2 = at(0.4, 1.9, -0.2, 0),
                   p3 = at(1.5, 1.6, 0.9, 0);
    svam_cells_options o;
    memset(s, 0, sizeof *s);
    if (svam_shape_box(ctx, sz, &p0, s->comp + 0) || svam_shape_box(ctx, sz2, &p1, s->comp + 1) ||
        svam_shape_sphere(ctx, 0.5, 8, 12, &p2, s->comp + 2) ||
        svam_shape_cylinder(ctx, 0.3, 0.8, 12, &p3, s->comp + 3))
        return 0;
    s->n = 4;
    svam_cells_options_init(&o);
    o.spacing = h;
    return svam_voronoi_cells(ctx, s->comp, s->n, &o, &s->cells) == SVAM_OK;
}

static int demo_scene(svam_ctx *ctx, scene *s)
{
    svam_mesh *comps = NULL, outline;
    const char *const *names;
    size_t n = 0, c;
    svam_cells_options o;
    memset(s, 0, sizeof *s);
    if (svam_demo_circuit(ctx, &comps, &names, &n, &outline))
        return 0;
    for (c = 0; c < n && c < MAXC; c++)
        s->comp[c] = comps[c];
    for (; c < n; c++)
        svam_mesh_free(ctx, comps + c);
    s->n = n < MAXC ? n : MAXC;
    svam_free(ctx, comps);
    svam_cells_options_init(&o);
    o.has_extra_bbox = 1;
    svam_mesh_bbox(&outline, o.extra_bbox);
    svam_mesh_free(ctx, &outline);
    return n <= MAXC && svam_voronoi_cells(ctx, s->comp, s->n, &o, &s->cells) == SVAM_OK;
}

/* Two boxes facing each other, one turned: the smallest scene with short edges. */
static int two_box_scene(svam_ctx *ctx, double h, scene *s)
{
    double sz[3] = {1.0, 0.6, 0.4};
    svam_placement p0 = at(0, 0, 0, 0), p1 = at(1.6, 0.2, 0.1, 23);
    svam_cells_options o;
    memset(s, 0, sizeof *s);
    if (svam_shape_box(ctx, sz, &p0, s->comp + 0) || svam_shape_box(ctx, sz, &p1, s->comp + 1))
        return 0;
    s->n = 2;
    svam_cells_options_init(&o);
    o.spacing = h;
    o.box_scale = 2;
    return svam_voronoi_cells(ctx, s->comp, s->n, &o, &s->cells) == SVAM_OK;
}


static int cmp_pos(const void *x, const void *y)
{
    const double *a = *(const double *const *)x, *b = *(const double *const *)y;
    int k;
    for (k = 0; k < 3; k++)
        if (a[k] != b[k])
            return a[k] < b[k] ? -1 : 1;
    return 0;
}

typedef struct hitq {
    const svam_cells *cells;
    const double *tri[3];
    size_t hits;
} hitq;

static svam_status facet_hit(void *user, uint32_t i)
{
    hitq *q = (hitq *)user;
    const double *f[3];
    int k;
    for (k = 0; k < 3; k++)
        f[k] = q->cells->V + 3 * (size_t)q->cells->T[3 * (size_t)i + k];
    q->hits += svam_tri_tri_intersect(f, q->tri) != 0;
    return SVAM_OK;
}

/* Facets of the complex meeting component triangles (exact). */
static size_t facets_meeting_components(svam_ctx *ctx, const scene *s)
{
    svam__bvh bvh;
    size_t t, c;
    double *boxes = (double *)malloc(6 * s->cells.nt * sizeof(double) + 1);
    svam_mesh cm;
    hitq q;
    memset(&cm, 0, sizeof cm);
    cm.V = s->cells.V, cm.nv = s->cells.nv, cm.T = s->cells.T, cm.nt = s->cells.nt;
    for (t = 0; t < s->cells.nt; t++)
        svam__tri_box(&cm, t, boxes + 6 * t);
    if (!CHECK(svam__bvh_build(ctx, boxes, s->cells.nt, &bvh) == SVAM_OK)) {
        free(boxes);
        return 1;
    }
    q.cells = &s->cells, q.hits = 0;
    for (c = 0; c < s->n; c++)
        for (t = 0; t < s->comp[c].nt; t++) {
            double b[6];
            int k;
            for (k = 0; k < 3; k++)
                q.tri[k] = s->comp[c].V + 3 * (size_t)s->comp[c].T[3 * t + k];
            svam__tri_box(s->comp + c, t, b);
            CHECK(svam__bvh_query(ctx, &bvh, b, facet_hit, &q) == SVAM_OK);
        }
    svam__bvh_free(ctx, &bvh);
    free(boxes);
    return q.hits;
}

/* Every invariant the cleaning must keep. */
static void check_cells(svam_ctx *ctx, const scene *s)
{
    const svam_cells *cl = &s->cells;
    size_t c, t, v, dup = 0, unref = 0;
    double sum = 0, boxvol = 1;
    unsigned char *used = (unsigned char *)calloc(cl->nv + 1, 1);
    const double **pos = (const double **)malloc((cl->nv + 1) * sizeof *pos);
    for (t = 0; t < 3 * cl->nt; t++)
        used[cl->T[t]] = 1;
    for (v = 0; v < cl->nv; v++)
        unref += !used[v], pos[v] = cl->V + 3 * v;
    qsort(pos, cl->nv, sizeof *pos, cmp_pos);
    for (v = 1; v < cl->nv; v++)
        dup += cmp_pos(pos + v - 1, pos + v) == 0;
    CHECK_MSG(unref == 0, "%lu unreferenced vertices", (unsigned long)unref);
    CHECK_MSG(dup == 0, "%lu duplicate positions", (unsigned long)dup);
    free(used), free(pos);
    for (c = 0; c < cl->ncomp; c++) {
        svam_mesh m;
        svam_mesh_report r;
        size_t i;
        memset(&m, 0, sizeof m);
        if (!CHECK(svam_cells_extract(ctx, cl, c, &m) == SVAM_OK))
            continue;
        CHECK(svam_mesh_diagnose(ctx, &m, NULL, &r) == SVAM_OK);
        CHECK_MSG(r.closed && r.outward && r.boundary_edges == 0 && r.nonmanifold_edges == 0 &&
                      r.misoriented_edges == 0 && r.nonmanifold_vertices == 0 &&
                      r.degenerate_triangles == 0 && r.duplicate_triangles == 0 &&
                      r.self_intersections_tested && r.self_intersections == 0,
                  "cell %lu: closed %d outward %d boundary %lu nonmanifold %lu/%lu misoriented %lu "
                  "degenerate %lu duplicate %lu self-intersections %lu",
                  (unsigned long)c, r.closed, r.outward, (unsigned long)r.boundary_edges,
                  (unsigned long)r.nonmanifold_edges, (unsigned long)r.nonmanifold_vertices,
                  (unsigned long)r.misoriented_edges, (unsigned long)r.degenerate_triangles,
                  (unsigned long)r.duplicate_triangles, (unsigned long)r.self_intersections);
        CHECK_NEAR(r.volume, cl->cell_volume[c], 1e-9);
        sum += cl->cell_volume[c];
        for (i = 0; i < s->comp[c].nv; i++) {
            double w = svam_mesh_winding_number(&m, s->comp[c].V + 3 * i);
            if (!CHECK_MSG(fabs(w - 1) < 1e-6, "component %lu vertex %lu winding %g",
                           (unsigned long)c, (unsigned long)i, w))
                break;
        }
        svam_mesh_free(ctx, &m);
    }
    for (c = 0; c < 3; c++)
        boxvol *= cl->box[c + 3] - cl->box[c];
    CHECK_NEAR(sum, boxvol, 1e-9 * boxvol);
    CHECK(facets_meeting_components(ctx, s) == 0);
}

static size_t edges_shorter(const svam_cells *cl, double d)
{
    size_t t, n = 0;
    int k;
    /* an interior edge is in >= 2 triangles: count each half-edge with u < v once per
       triangle, then it is an upper bound on distinct edges times the max valence */
    for (t = 0; t < cl->nt; t++)
        for (k = 0; k < 3; k++) {
            uint32_t u = cl->T[3 * t + k], v = cl->T[3 * t + (k + 1) % 3];
            const double *p = cl->V + 3 * (size_t)u, *q = cl->V + 3 * (size_t)v;
            double l = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                            (p[2] - q[2]) * (p[2] - q[2]));
            n += u < v && l < d;
        }
    return n;
}

TEST(clean_mixed_scene_keeps_cells_closed_embedded_and_partitioning)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_cells_clean_report rep;
    size_t nt0, short0;
    test_ctx_init(&ctx, &ta);
    if (!CHECK(mixed_scene(&ctx, 0.15, &s)))
        return;
    nt0 = s.cells.nt;
    short0 = edges_shorter(&s.cells, 0.2 * s.cells.spacing);
    CHECK_STATUS(svam_cells_clean(&ctx, &s.cells, s.comp, s.n, NULL, &rep), SVAM_OK);
    CHECK(rep.struct_size == sizeof rep);
    CHECK(rep.removed_triangles == nt0 - s.cells.nt);
    CHECK(rep.collapsed_edges > 0 && short0 > 0);
    CHECK(rep.min_edge_after >= rep.min_edge_before);
    CHECK_MSG(edges_shorter(&s.cells, 0.2 * s.cells.spacing) <= 2 * rep.short_edges_left,
              "%lu short half-edges, %lu reported", (unsigned long)edges_shorter(&s.cells, 0.2 * s.cells.spacing),
              (unsigned long)rep.short_edges_left);
    CHECK_MSG(rep.short_edges_left * 10 < short0, "%lu of %lu short edges left",
              (unsigned long)rep.short_edges_left, (unsigned long)short0);
    check_cells(&ctx, &s);
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
}

TEST(clean_demo_circuit_short_edges_drop_to_near_zero)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_cells_clean_report rep;
    size_t tiny0, short0, tiny1;
    double h;
    test_ctx_init(&ctx, &ta);
    if (!CHECK(demo_scene(&ctx, &s)))
        return;
    h = s.cells.spacing;
    tiny0 = edges_shorter(&s.cells, h / 100), short0 = edges_shorter(&s.cells, 0.2 * h);
    CHECK(tiny0 > 1000);
    CHECK_STATUS(svam_cells_clean(&ctx, &s.cells, s.comp, s.n, NULL, &rep), SVAM_OK);
    tiny1 = edges_shorter(&s.cells, h / 100);
    CHECK_MSG(tiny1 <= 20, "%lu edges < h/100 left (of %lu)", (unsigned long)tiny1, (unsigned long)tiny0);
    CHECK_MSG(rep.short_edges_left * 20 < short0, "%lu of %lu edges < 0.2 h left",
              (unsigned long)rep.short_edges_left, (unsigned long)short0);
    check_cells(&ctx, &s);
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
}

static int cells_equal(const svam_cells *a, const svam_cells *b)
{
    return a->nv == b->nv && a->nt == b->nt && a->ncomp == b->ncomp &&
           !memcmp(a->V, b->V, 3 * a->nv * sizeof(double)) &&
           !memcmp(a->T, b->T, 3 * a->nt * sizeof(uint32_t)) &&
           !memcmp(a->label, b->label, 2 * a->nt * sizeof(int32_t)) &&
           !memcmp(a->cell_first, b->cell_first, (a->ncomp + 1) * sizeof(uint32_t)) &&
           !memcmp(a->cell_tris, b->cell_tris, a->cell_first[a->ncomp] * sizeof(uint32_t)) &&
           !memcmp(a->cell_flip, b->cell_flip, a->cell_first[a->ncomp]) &&
           !memcmp(a->cell_volume, b->cell_volume, a->ncomp * sizeof(double));
}

/* A malloc'd snapshot of the arrays cells_equal compares. */
static svam_cells snapshot(const svam_cells *c)
{
    svam_cells s = *c;
    size_t nct = c->cell_first[c->ncomp];
    s.V = (double *)malloc(3 * c->nv * sizeof(double) + 1);
    s.T = (uint32_t *)malloc(3 * c->nt * sizeof(uint32_t) + 1);
    s.label = (int32_t *)malloc(2 * c->nt * sizeof(int32_t) + 1);
    s.cell_first = (uint32_t *)malloc((c->ncomp + 1) * sizeof(uint32_t));
    s.cell_tris = (uint32_t *)malloc(nct * sizeof(uint32_t) + 1);
    s.cell_flip = (unsigned char *)malloc(nct + 1);
    s.cell_volume = (double *)malloc(c->ncomp * sizeof(double) + 1);
    memcpy(s.V, c->V, 3 * c->nv * sizeof(double));
    memcpy(s.T, c->T, 3 * c->nt * sizeof(uint32_t));
    memcpy(s.label, c->label, 2 * c->nt * sizeof(int32_t));
    memcpy(s.cell_first, c->cell_first, (c->ncomp + 1) * sizeof(uint32_t));
    memcpy(s.cell_tris, c->cell_tris, nct * sizeof(uint32_t));
    memcpy(s.cell_flip, c->cell_flip, nct);
    memcpy(s.cell_volume, c->cell_volume, c->ncomp * sizeof(double));
    return s;
}

static void snapshot_free(svam_cells *s)
{
    free(s->V), free(s->T), free(s->label), free(s->cell_first), free(s->cell_tris);
    free(s->cell_flip), free(s->cell_volume);
}

TEST(clean_allocation_failures_leave_cells_unchanged_and_leak_nothing)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s, ref;
    svam_cells snap;
    long k, live;
    int succeeded = 0;
    test_ctx_init(&ctx, &ta);
    if (!CHECK(two_box_scene(&ctx, 0.3, &s)) || !CHECK(two_box_scene(&ctx, 0.3, &ref)))
        return;
    CHECK_STATUS(svam_cells_clean(&ctx, &ref.cells, ref.comp, ref.n, NULL, NULL), SVAM_OK);
    CHECK(ref.cells.nt < s.cells.nt);
    snap = snapshot(&s.cells);
    live = ta.live_blocks;
    for (k = 1; !succeeded && k < 100000; k++) {
        svam_status st;
        ta.fail_at = ta.total_allocs + k;
        st = svam_cells_clean(&ctx, &s.cells, s.comp, s.n, NULL, NULL);
        ta.fail_at = 0;
        if (st == SVAM_OK) {
            succeeded = 1;
            CHECK(cells_equal(&s.cells, &ref.cells));
        } else {
            if (!CHECK_STATUS(st, SVAM_E_NOMEM) || !CHECK(cells_equal(&s.cells, &snap)) ||
                !CHECK_MSG(ta.live_blocks == live, "fail at %ld: %ld blocks leaked", k,
                           ta.live_blocks - live))
                break;
        }
    }
    CHECK(succeeded && k > 5);
    snapshot_free(&snap);
    scene_free(&ctx, &s);
    scene_free(&ctx, &ref);
    CHECK_NO_LEAKS(&ta);
}

TEST(clean_is_deterministic_and_stable_on_its_result)
{
    svam_ctx ctx;
    test_alloc ta;
    scene a, b;
    svam_cells_clean_report ra, rb;
    svam_cells snap;
    test_ctx_init(&ctx, &ta);
    if (!CHECK(mixed_scene(&ctx, 0.2, &a)) || !CHECK(mixed_scene(&ctx, 0.2, &b)))
        return;
    CHECK_STATUS(svam_cells_clean(&ctx, &a.cells, a.comp, a.n, NULL, &ra), SVAM_OK);
    CHECK_STATUS(svam_cells_clean(&ctx, &b.cells, b.comp, b.n, NULL, &rb), SVAM_OK);
    CHECK(cells_equal(&a.cells, &b.cells));
    CHECK(ra.collapsed_edges == rb.collapsed_edges && ra.short_edges_left == rb.short_edges_left);
    /* cleaning its own result again keeps every invariant and leaves no more short edges */
    snap = snapshot(&a.cells);
    CHECK_STATUS(svam_cells_clean(&ctx, &a.cells, a.comp, a.n, NULL, &rb), SVAM_OK);
    CHECK(rb.short_edges_left <= ra.short_edges_left);
    CHECK(a.cells.nv <= snap.nv);
    check_cells(&ctx, &a);
    snapshot_free(&snap);
    scene_free(&ctx, &a);
    scene_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

TEST(clean_rejects_bad_arguments_and_keeps_features)
{
    svam_ctx ctx;
    test_alloc ta;
    scene s;
    svam_cells_clean_options o;
    svam_cells_clean_report rep;
    size_t v, corners = 0;
    test_ctx_init(&ctx, &ta);
    if (!CHECK(mixed_scene(&ctx, 0.3, &s)))
        return;
    svam_cells_clean_options_init(&o);
    CHECK_STATUS(svam_cells_clean(&ctx, &s.cells, s.comp, s.n - 1, &o, &rep), SVAM_E_INVALID_ARG);
    o.min_edge = -1;
    CHECK_STATUS(svam_cells_clean(&ctx, &s.cells, s.comp, s.n, &o, &rep), SVAM_E_INVALID_ARG);
    o.min_edge = 0.5 * s.cells.spacing; /* aggressive */
    o.max_normal_turn_deg = 45;
    CHECK_STATUS(svam_cells_clean(&ctx, &s.cells, s.comp, s.n, &o, &rep), SVAM_OK);
    /* the 8 box corners survive any cleaning */
    for (v = 0; v < s.cells.nv; v++) {
        int k, on = 0;
        for (k = 0; k < 3; k++)
            on += s.cells.V[3 * v + k] == s.cells.box[k] || s.cells.V[3 * v + k] == s.cells.box[k + 3];
        corners += on == 3;
    }
    CHECK(corners == 8);
    check_cells(&ctx, &s);
    scene_free(&ctx, &s);
    CHECK_NO_LEAKS(&ta);
}

TEST(clean_without_decimation_keeps_more_of_the_walls_and_every_invariant)
{
    svam_ctx ctx;
    test_alloc ta;
    scene a, b;
    svam_cells_clean_options o;
    svam_cells_clean_report ra, rb;
    test_ctx_init(&ctx, &ta);
    if (!CHECK(mixed_scene(&ctx, 0.15, &a)) || !CHECK(mixed_scene(&ctx, 0.15, &b)))
        return;
    svam_cells_clean_options_init(&o);
    o.decimate_turn_deg = -1;
    CHECK_STATUS(svam_cells_clean(&ctx, &a.cells, a.comp, a.n, &o, &ra), SVAM_OK);
    CHECK_STATUS(svam_cells_clean(&ctx, &b.cells, b.comp, b.n, NULL, &rb), SVAM_OK);
    CHECK(a.cells.nt > b.cells.nt);
    CHECK(ra.collapsed_edges > 0 && ra.flipped_edges > 0);
    check_cells(&ctx, &a);
    scene_free(&ctx, &a);
    scene_free(&ctx, &b);
    CHECK_NO_LEAKS(&ta);
}

static const test_case cases[] = {
    T(clean_mixed_scene_keeps_cells_closed_embedded_and_partitioning),
    T(clean_demo_circuit_short_edges_drop_to_near_zero),
    T(clean_allocation_failures_leave_cells_unchanged_and_leak_nothing),
    T(clean_is_deterministic_and_stable_on_its_result),
    T(clean_rejects_bad_arguments_and_keeps_features),
    T(clean_without_decimation_keeps_more_of_the_walls_and_every_invariant),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
