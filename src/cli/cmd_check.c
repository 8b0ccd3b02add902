/* cli/cmd_check.c — `svam check`: diagnose mesh files (text or JSON), optionally repair.
 * Based on: the mesh diagnosis and repairs of svam/mesh.h. */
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
    double tol;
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
            "  --repair LIST       comma list of: weld, weld=TOL (merge vertices closer than\n"
            "                      TOL), degenerate, duplicates, orient (consistent and\n"
            "                      outward), outward, unreferenced, all; needs -o and one FILE\n"
            "  -o OUT              where the repaired mesh goes (format by extension)\n"
            "Exit status: 0 every file is a valid solid (after repair, if asked), 1 some is\n"
            "not, 2 a file cannot be read or written, or bad usage.\n");
}

static int parse_tolerance(const char *s, double *tol)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !(v > 0) || !isfinite(v))
        return 0;
    *tol = v;
    return 1;
}

/* "weld,degenerate,weld=0.001" -> flags */
static int parse_repair(const char *list, check_args *a)
{
    char buf[512], *tok, *save = NULL;
    size_t n = strlen(list);
    if (n == 0 || n >= sizeof buf)
        return 0;
    memcpy(buf, list, n + 1);
    for (tok = buf; tok; tok = save) {
        save = strchr(tok, ',');
        if (save)
            *save++ = '\0';
        if (!strcmp(tok, "weld"))
            a->repair |= SVAM_REPAIR_WELD;
        else if (!strncmp(tok, "weld=", 5)) {
            if (!parse_tolerance(tok + 5, &a->tol)) {
                fprintf(stderr, "svam check: weld tolerance '%s' is not a positive number\n",
                        tok + 5);
                return 0;
            }
            a->repair |= SVAM_REPAIR_WELD_NEAR;
        } else if (!strcmp(tok, "degenerate"))
            a->repair |= SVAM_REPAIR_DEGENERATE;
        else if (!strcmp(tok, "duplicates"))
            a->repair |= SVAM_REPAIR_DUPLICATES;
        else if (!strcmp(tok, "orient"))
            a->repair |= SVAM_REPAIR_ORIENT | SVAM_REPAIR_OUTWARD;
        else if (!strcmp(tok, "outward"))
            a->repair |= SVAM_REPAIR_OUTWARD;
        else if (!strcmp(tok, "unreferenced"))
            a->repair |= SVAM_REPAIR_UNREFERENCED;
        else if (!strcmp(tok, "all"))
            a->repair |= SVAM_REPAIR_ALL;
        else {
            fprintf(stderr, "svam check: unknown repair '%s' (try svam check --help)\n", tok);
            return 0;
        }
    }
    return 1;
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
            if (!parse_repair(argv[++i], a))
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

static void json_repair(FILE *f, const svam_repair_report *rr)
{
    fprintf(f, "\"vertices_welded\":%zu,\"vertices_welded_near\":%zu,"
               "\"degenerate_removed\":%zu,\"duplicates_removed\":%zu,"
               "\"triangles_flipped\":%zu,\"shells_nonorientable\":%zu,"
               "\"shells_flipped\":%zu,\"shells_outward_skipped\":%zu,"
               "\"unreferenced_removed\":%zu",
            rr->vertices_welded, rr->vertices_welded_near, rr->degenerate_removed,
            rr->duplicates_removed, rr->triangles_flipped, rr->shells_nonorientable,
            rr->shells_flipped, rr->shells_outward_skipped, rr->unreferenced_removed);
}

static void text_repair(FILE *f, const char *out, const svam_repair_report *rr)
{
    fprintf(f, "repaired -> %s: welded %zu vertices (exact) and %zu (near), dropped %zu "
               "degenerate and %zu duplicate triangles, flipped %zu triangles and %zu shells, "
               "%zu non-orientable shells, %zu shells left (open or inconsistent), dropped "
               "%zu unused vertices\n",
            out, rr->vertices_welded, rr->vertices_welded_near, rr->degenerate_removed,
            rr->duplicates_removed, rr->triangles_flipped, rr->shells_flipped,
            rr->shells_nonorientable, rr->shells_outward_skipped, rr->unreferenced_removed);
}

/* Repair m into a->out and diagnose the result into *after. 0 ok, 2 failure. */
static int repair_and_write(svam_ctx *ctx, const check_args *a, const svam_mesh *m,
                            const svam_diagnose_options *dopt, svam_repair_report *rr,
                            svam_mesh_report *after)
{
    svam_repair_options ro;
    svam_mesh fixed;
    svam_status st;
    svam_repair_options_init(&ro);
    ro.flags = a->repair;
    ro.weld_tolerance = a->tol;
    st = svam_mesh_repair(ctx, m, &ro, &fixed, rr);
    if (st == SVAM_OK)
        st = svam_mesh_diagnose(ctx, &fixed, dopt, after);
    if (st == SVAM_OK)
        st = svam_io_write_mesh(ctx, a->out, &fixed, SVAM_FORMAT_AUTO);
    svam_mesh_free(ctx, &fixed);
    if (st != SVAM_OK) {
        fprintf(stderr, "svam check: %s\n", ctx->message);
        return 2;
    }
    return 0;
}

/* Returns 0 valid solid, 1 not, 2 cannot be read/repaired/written. */
static int check_one(const check_args *a, const char *file)
{
    svam_ctx ctx;
    svam_mesh m;
    svam_mesh_report r, after;
    svam_repair_report rr;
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
    if (a->repair) {
        if (repair_and_write(&ctx, a, &m, &dopt, &rr, &after) != 0) {
            svam_mesh_free(&ctx, &m);
            return 2;
        }
        rc = svam_mesh_report_is_solid(&after) ? 0 : 1;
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
            json_repair(stdout, &rr);
            printf(",\"result\":{");
            json_report(stdout, &after);
            printf("}}");
        }
        printf("}\n");
    } else {
        text_report(stdout, file, &r);
        if (a->repair) {
            text_repair(stdout, a->out, &rr);
            text_report(stdout, a->out, &after);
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
