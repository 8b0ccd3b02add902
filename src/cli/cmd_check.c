/* cli/cmd_check.c — `svam check`: diagnose mesh files (text or JSON), optionally repair.
 * Based on: the mesh diagnosis and repairs of svam/mesh.h. */
#include "svam/csg.h"
#include "svam/io.h"
#include "svam/mesh.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cli_util.h"

int svam_cli_check(int argc, char **argv);

typedef struct check_args {
    int json;
    int skip_intersections;
    unsigned repair;
    double tol;        /* 0: automatic */
    size_t max_hole;   /* holes=N */
    const char *out;
    int first_file, nfiles;
} check_args;

static void check_usage(FILE *f)
{
    fprintf(f,
            "usage: svam check [--json] [--no-intersections] [--repair LIST -o OUT] FILE...\n"
            "Diagnose triangle meshes (STL binary/ASCII, OBJ, VRML 2.0 .wrl): boundary,\n"
            "non-manifold and misoriented edges, non-manifold vertices, degenerate and\n"
            "duplicate triangles, self-intersecting triangle pairs (exact), shells, closed,\n"
            "oriented, outward, volume, bounding box. Vertices are welded by exact\n"
            "coordinates first.\n"
            "  --json              one JSON object per file on stdout\n"
            "  --no-intersections  skip the self-intersection test (the expensive part)\n"
            "  --repair LIST       comma list of (applied in this order whatever the list's):\n"
            "                        weld        merge vertices with identical coordinates\n"
            "                        weld=TOL    also merge vertices closer than TOL;\n"
            "                        weld=auto   TOL = 0.001 x the median edge length\n"
            "                        tjunctions  split edges at vertices within TOL of them\n"
            "                        degenerate  drop repeated-vertex triangles, flip or\n"
            "                                    collapse zero-area ones (never deleting one\n"
            "                                    the surface needs)\n"
            "                        duplicates  drop repeated triangles\n"
            "                        holes[=N]   fill holes of up to N edges (default 100)\n"
            "                        orient      consistent and outward orientation\n"
            "                        outward     outward orientation of closed shells\n"
            "                        union       unite overlapping or self-crossing shells\n"
            "                                    (exact Boolean)\n"
            "                        unreferenced  drop unused vertices\n"
            "                        all         all of these, weld=auto unless weld=TOL\n"
            "                      needs -o and one FILE; OUT is written only when the\n"
            "                      repaired mesh is a valid solid\n"
            "  -o OUT              where the repaired mesh goes (format by extension)\n"
            "Exit status: 0 every file is a valid solid (after repair, if asked), 1 some is\n"
            "not (or the repair could not make it one: nothing written), 2 a file cannot be\n"
            "read or written, or bad usage.\n");
}

/* 0 ok, 1 help printed, 2 usage error */
static int parse_check_args(int argc, char **argv, check_args *a)
{
    int i;
    memset(a, 0, sizeof *a);
    for (i = 1; i < argc; i++) {
        const char *s = argv[i];
        if (!strcmp(s, "--")) {
            i++;
            break;
        }
        if (s[0] != '-' || s[1] == '\0')
            break;
        if (!strcmp(s, "--help") || !strcmp(s, "-h")) {
            check_usage(stdout);
            return 1;
        } else if (!strcmp(s, "--json")) {
            a->json = 1;
        } else if (!strcmp(s, "--no-intersections")) {
            a->skip_intersections = 1;
        } else if (!strcmp(s, "--repair") && i + 1 < argc) {
            if (!svam_cli_parse_repair("svam check", argv[++i], &a->repair, &a->tol, &a->max_hole))
                return 2;
        } else if (!strcmp(s, "-o") && i + 1 < argc) {
            a->out = argv[++i];
        } else {
            fprintf(stderr, "svam check: unknown or incomplete option '%s' (try --help)\n", s);
            return 2;
        }
    }
    a->first_file = i;
    a->nfiles = argc - i;
    if (a->nfiles == 0) {
        fprintf(stderr, "svam check: no FILE given (try svam check --help)\n");
        return 2;
    }
    if ((a->repair != 0) != (a->out != NULL) || (a->out && a->nfiles != 1)) {
        fprintf(stderr, "svam check: --repair and -o OUT go together, with one FILE\n");
        return 2;
    }
    return 0;
}

static const char *tf(int b) { return b ? "true" : "false"; }

static void json_pair(FILE *f, int *first, const char *key, const uint32_t *p)
{
    if (p[0] == SVAM_NONE)
        return;
    fprintf(f, "%s\"%s\":[%lu,%lu]", *first ? "" : ",", key, (unsigned long)p[0],
            (unsigned long)p[1]);
    *first = 0;
}

static void json_one(FILE *f, int *first, const char *key, uint32_t v)
{
    if (v == SVAM_NONE)
        return;
    fprintf(f, "%s\"%s\":%lu", *first ? "" : ",", key, (unsigned long)v);
    *first = 0;
}

/* "first": the first offending element of each defect (input indices, 0-based) */
static void json_offenders(FILE *f, const svam_mesh_report *r)
{
    int first = 1;
    fprintf(f, ",\"first\":{");
    json_pair(f, &first, "boundary_edge", r->first_boundary_edge);
    json_pair(f, &first, "nonmanifold_edge", r->first_nonmanifold_edge);
    json_pair(f, &first, "misoriented_edge", r->first_misoriented_edge);
    json_one(f, &first, "nonmanifold_vertex", r->first_nonmanifold_vertex);
    json_one(f, &first, "degenerate_triangle", r->first_degenerate_triangle);
    json_pair(f, &first, "duplicate_triangles", r->first_duplicate_triangle);
    json_pair(f, &first, "intersecting_triangles", r->first_intersecting_pair);
    json_one(f, &first, "inverted_shell_triangle", r->first_inverted_shell_triangle);
    fputc('}', f);
}

static void json_report(FILE *f, const svam_mesh_report *r)
{
    char text[SVAM_MESSAGE_SIZE];
    svam_mesh_report_describe(r, text, sizeof text);
    fprintf(f, "\"triangles\":%zu,\"vertices\":%zu,\"boundary_edges\":%zu,"
               "\"nonmanifold_edges\":%zu,\"misoriented_edges\":%zu,"
               "\"nonmanifold_vertices\":%zu,\"degenerate_triangles\":%zu,"
               "\"duplicate_triangles\":%zu,",
            r->triangles, r->vertices, r->boundary_edges, r->nonmanifold_edges,
            r->misoriented_edges, r->nonmanifold_vertices, r->degenerate_triangles,
            r->duplicate_triangles);
    if (r->self_intersections_tested)
        fprintf(f, "\"self_intersections\":%zu,", r->self_intersections);
    else
        fprintf(f, "\"self_intersections\":null,");
    fprintf(f, "\"shells\":%zu,\"closed\":%s,\"oriented\":%s,\"outward\":%s,"
               "\"volume\":%.17g,\"bbox\":[%.17g,%.17g,%.17g,%.17g,%.17g,%.17g],"
               "\"unreferenced_vertices\":%zu,\"solid\":%s,\"defect\":",
            r->shells, tf(r->closed), tf(r->oriented), tf(r->outward), r->volume, r->bbox[0],
            r->bbox[1], r->bbox[2], r->bbox[3], r->bbox[4], r->bbox[5],
            r->unreferenced_vertices, tf(svam_mesh_report_is_solid(r)));
    if (svam_mesh_report_is_solid(r))
        fprintf(f, "null");
    else
        svam_cli_json_string(f, text);
    json_offenders(f, r);
}

static void first_edge(FILE *f, const char *what, size_t n, const uint32_t *e)
{
    if (n)
        fprintf(f, "  first %s: vertices %lu-%lu\n", what, (unsigned long)e[0],
                (unsigned long)e[1]);
}

/* where to look: the first element of every kind of defect (input indices, 0-based) */
static void text_offenders(FILE *f, const svam_mesh_report *r)
{
    first_edge(f, "boundary edge", r->boundary_edges, r->first_boundary_edge);
    first_edge(f, "non-manifold edge", r->nonmanifold_edges, r->first_nonmanifold_edge);
    first_edge(f, "misoriented edge", r->misoriented_edges, r->first_misoriented_edge);
    if (r->nonmanifold_vertices)
        fprintf(f, "  first non-manifold vertex: %lu\n",
                (unsigned long)r->first_nonmanifold_vertex);
    if (r->degenerate_triangles)
        fprintf(f, "  first degenerate triangle: %lu\n",
                (unsigned long)r->first_degenerate_triangle);
    if (r->duplicate_triangles)
        fprintf(f, "  first duplicate triangles: %lu and %lu\n",
                (unsigned long)r->first_duplicate_triangle[0],
                (unsigned long)r->first_duplicate_triangle[1]);
    if (r->self_intersections)
        fprintf(f, "  first intersecting triangles: %lu and %lu\n",
                (unsigned long)r->first_intersecting_pair[0],
                (unsigned long)r->first_intersecting_pair[1]);
    if (r->first_inverted_shell_triangle != SVAM_NONE)
        fprintf(f, "  first inside-out shell: the one with triangle %lu\n",
                (unsigned long)r->first_inverted_shell_triangle);
}

static void text_report(FILE *f, const char *file, const svam_mesh_report *r)
{
    char text[SVAM_MESSAGE_SIZE];
    svam_mesh_report_describe(r, text, sizeof text);
    if (svam_mesh_report_is_solid(r))
        fprintf(f, "%s: valid solid\n", file);
    else
        fprintf(f, "%s: NOT a valid solid: %s\n", file, text);
    fprintf(f, "  triangles %zu, vertices %zu (welded), shells %zu, volume %.17g\n",
            r->triangles, r->vertices, r->shells, r->volume);
    fprintf(f, "  bbox [%.17g %.17g %.17g] .. [%.17g %.17g %.17g]\n", r->bbox[0], r->bbox[1],
            r->bbox[2], r->bbox[3], r->bbox[4], r->bbox[5]);
    fprintf(f, "  boundary edges %zu, non-manifold edges %zu, misoriented edges %zu, "
               "non-manifold vertices %zu\n",
            r->boundary_edges, r->nonmanifold_edges, r->misoriented_edges,
            r->nonmanifold_vertices);
    fprintf(f, "  degenerate triangles %zu, duplicate triangles %zu, ", r->degenerate_triangles,
            r->duplicate_triangles);
    if (r->self_intersections_tested)
        fprintf(f, "self-intersecting pairs %zu\n", r->self_intersections);
    else
        fprintf(f, "self-intersections not tested\n");
    fprintf(f, "  closed %s, oriented %s, outward %s\n", r->closed ? "yes" : "no",
            r->oriented ? "yes" : "no", r->outward ? "yes" : "no");
    text_offenders(f, r);
}

static void json_repair(FILE *f, const svam_repair_report *rr, const svam_csg_union_report *ur)
{
    size_t i;
    fprintf(f, "\"vertices_welded\":%zu,\"vertices_welded_near\":%zu,\"weld_tolerance\":%.17g,"
               "\"tjunctions_split\":%zu,\"tjunction_tolerance\":%.17g,"
               "\"degenerate_removed\":%zu,\"degenerate_flipped\":%zu,"
               "\"degenerate_collapsed\":%zu,\"degenerate_left\":%zu,\"duplicates_removed\":%zu,"
               "\"holes_found\":%zu,\"holes_filled\":%zu,\"hole_triangles_added\":%zu,"
               "\"hole_area_added\":%.17g,\"largest_hole_left\":%zu,\"holes_too_large\":%zu,"
               "\"holes_crossing\":%zu,\"holes\":[",
            rr->vertices_welded, rr->vertices_welded_near, rr->weld_tolerance_used,
            rr->tjunctions_split, rr->tjunction_tolerance_used, rr->degenerate_removed,
            rr->degenerate_flipped,
            rr->degenerate_collapsed, rr->degenerate_left, rr->duplicates_removed,
            rr->holes_found, rr->holes_filled, rr->hole_triangles_added, rr->hole_area_added,
            rr->largest_hole_left, rr->holes_too_large, rr->holes_crossing);
    for (i = 0; i < rr->nholes_listed; i++)
        fprintf(f, "%s{\"edges\":%zu,\"area\":%.17g,\"vertex\":%lu,\"filled\":%s}", i ? "," : "",
                rr->hole[i].edges, rr->hole[i].area, (unsigned long)rr->hole[i].first_vertex,
                rr->hole[i].filled == 1 ? "true" : "false");
    fprintf(f, "],\"triangles_flipped\":%zu,\"shells_nonorientable\":%zu,"
               "\"shells_crossing\":%zu,\"shells_flipped\":%zu,\"shells_outward_skipped\":%zu,"
               "\"unreferenced_removed\":%zu,\"union\":",
            rr->triangles_flipped, rr->shells_nonorientable, rr->shells_crossing,
            rr->shells_flipped, rr->shells_outward_skipped, rr->unreferenced_removed);
    if (!ur)
        fprintf(f, "null");
    else
        fprintf(f, "{\"united\":%s,\"shells_before\":%zu,\"shells_after\":%zu,"
                   "\"crossing_pairs\":%zu,\"volume_before\":%.17g,\"volume_after\":%.17g,"
                   "\"grid_step\":%.17g}",
                tf(ur->united), ur->shells_before, ur->shells_after, ur->crossing_pairs,
                ur->volume_before, ur->volume_after, ur->grid_step_used);
}

static void text_repair(FILE *f, const svam_repair_report *rr, const svam_csg_union_report *ur)
{
    char text[1024];
    svam_repair_report_describe(rr, text, sizeof text);
    fprintf(f, "repair: %s\n", text);
    if (ur && ur->united)
        fprintf(f, "union: %zu shells with %zu crossing triangle pairs -> %zu shells, volume "
                   "%.17g -> %.17g (exact Boolean, grid step %g)\n",
                ur->shells_before, ur->crossing_pairs, ur->shells_after, ur->volume_before,
                ur->volume_after, ur->grid_step_used);
    else if (ur)
        fprintf(f, "union: nothing to unite\n");
}

static int ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), k = strlen(suffix), i;
    if (n < k)
        return 0;
    for (i = 0; i < k; i++)
        if ((s[n - k + i] | 0x20) != suffix[i])
            return 0;
    return 1;
}

/* Repair m (svam_mesh_repair, then the exact self-union if asked) into *fixed and
 * diagnose it into *after. 0 done, 1 the mesh cannot be repaired (message printed),
 * 2 failure. */
static int repair_mesh(svam_ctx *ctx, const check_args *a, const svam_mesh *m,
                       const svam_diagnose_options *dopt, svam_repair_report *rr,
                       svam_csg_union_report *ur, svam_mesh *fixed, svam_mesh_report *after)
{
    svam_repair_options ro;
    svam_status st;
    svam_repair_options_init(&ro);
    ro.flags = a->repair;
    ro.weld_tolerance = a->tol;
    if (a->max_hole)
        ro.max_hole_edges = a->max_hole;
    st = svam_mesh_repair(ctx, m, &ro, fixed, rr);
    if (st == SVAM_OK)
        st = svam_mesh_diagnose(ctx, fixed, dopt, after);
    /* the union needs a closed mesh: an open one keeps the report of why it is open */
    if (st == SVAM_OK && (a->repair & SVAM_REPAIR_UNION) && after->closed &&
        !after->misoriented_edges && !svam_mesh_report_is_solid(after)) {
        svam_csg_options co;
        svam_mesh united;
        svam_csg_options_init(&co);
        co.float_output = ends_with(a->out, ".stl"); /* binary STL keeps the checked mesh */
        st = svam_csg_self_union(ctx, fixed, &co, &united, ur);
        svam_mesh_free(ctx, fixed);
        *fixed = united;
        if (st == SVAM_OK)
            st = svam_mesh_diagnose(ctx, fixed, dopt, after);
    }
    if (st != SVAM_OK) {
        svam_mesh_free(ctx, fixed);
        fprintf(stderr, "svam check: %s: cannot repair: %s\n", a->out, ctx->message);
        return st == SVAM_E_BAD_MESH ? 1 : 2;
    }
    return 0;
}

/* Why the repaired mesh is still not a solid, in the user's terms. */
static void explain_failure(FILE *f, const check_args *a, const svam_repair_report *rr,
                            const svam_mesh_report *after)
{
    char text[SVAM_MESSAGE_SIZE];
    svam_mesh_report_describe(after, text, sizeof text);
    fprintf(f, "svam check: the repaired mesh is still not a valid solid: %s; %s not written",
            text, a->out);
    if (rr->holes_too_large)
        fprintf(f, " (%zu holes are larger than holes=%zu, the largest %zu edges)",
                rr->holes_too_large, a->max_hole ? a->max_hole : (size_t)100,
                rr->largest_hole_left);
    else if (rr->largest_hole_left)
        fprintf(f, " (%zu holes could not be filled without crossing the mesh%s)",
                rr->holes_found - rr->holes_filled,
                a->repair & SVAM_REPAIR_UNION ? " or themselves" : "; add union");
    else if (after->nonmanifold_edges || after->nonmanifold_vertices)
        fprintf(f, " (non-manifold edges or vertices that no weld or union resolves)");
    else if (after->self_intersections && !(a->repair & SVAM_REPAIR_UNION))
        fprintf(f, " (add union to resolve crossing shells)");
    fputc('\n', f);
}

/* Returns 0 valid solid, 1 not, 2 cannot be read/repaired/written. *//* Returns 0 valid solid, 1 not, 2 cannot be read/repaired/written. */
static int check_one(const check_args *a, const char *file)
{
    svam_ctx ctx;
    svam_mesh m;
    svam_mesh_report r, after;
    svam_repair_report rr;
    svam_csg_union_report ur;
    svam_mesh fixed;
    svam_diagnose_options dopt;
    svam_status st;
    int rc;
    svam_ctx_init(&ctx);
    svam_diagnose_options_init(&dopt);
    dopt.skip_self_intersections = a->skip_intersections;
    st = svam_io_read_mesh(&ctx, file, NULL, &m);
    if (st == SVAM_OK)
        st = svam_mesh_diagnose(&ctx, &m, &dopt, &r);
    if (st != SVAM_OK) {
        fprintf(stderr, "svam check: %s\n", ctx.message);
        svam_mesh_free(&ctx, &m);
        return 2;
    }
    rc = svam_mesh_report_is_solid(&r) ? 0 : 1;
    memset(&ur, 0, sizeof ur);
    if (a->repair) {
        rc = repair_mesh(&ctx, a, &m, &dopt, &rr, &ur, &fixed, &after);
        if (rc != 0) {
            svam_mesh_free(&ctx, &m);
            return rc;
        }
        rc = svam_mesh_report_is_solid(&after) ? 0 : 1;
        if (rc == 0 && svam_io_write_mesh(&ctx, a->out, &fixed, SVAM_FORMAT_AUTO) != SVAM_OK) {
            fprintf(stderr, "svam check: %s\n", ctx.message);
            rc = 2;
        }
        svam_mesh_free(&ctx, &fixed);
        if (rc == 2) {
            svam_mesh_free(&ctx, &m);
            return 2;
        }
    }
    svam_mesh_free(&ctx, &m);
    if (a->json) {
        printf("{\"file\":");
        svam_cli_json_string(stdout, file);
        putchar(',');
        json_report(stdout, &r);
        if (a->repair) {
            printf(",\"repair\":{\"output\":");
            svam_cli_json_string(stdout, a->out);
            putchar(',');
            json_repair(stdout, &rr, (a->repair & SVAM_REPAIR_UNION) ? &ur : NULL);
            printf(",\"result\":{");
            json_report(stdout, &after);
            printf("}}");
        }
        printf("}\n");
    } else {
        text_report(stdout, file, &r);
        if (a->repair) {
            text_repair(stdout, &rr, (a->repair & SVAM_REPAIR_UNION) ? &ur : NULL);
            text_report(stdout, a->out, &after);
            if (rc == 1)
                explain_failure(stderr, a, &rr, &after);
        }
    }
    return rc;
}

int svam_cli_check(int argc, char **argv)
{
    check_args a;
    int i, worst = 0, rc = parse_check_args(argc, argv, &a);
    if (rc == 1)
        return 0;
    if (rc == 2)
        return 2;
    for (i = 0; i < a.nfiles; i++) {
        rc = check_one(&a, argv[a.first_file + i]);
        if (rc > worst)
            worst = rc;
    }
    fflush(stdout);
    return worst;
}
