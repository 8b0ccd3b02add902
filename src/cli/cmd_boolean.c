/* cli/cmd_boolean.c — `svam boolean A (intersect|union|difference) B -o OUT`: the exact
 * Boolean of two closed meshes, written in the format of OUT's extension.
 * Based on: svam/csg.h (plane-based exact Booleans). */
#include "svam/csg.h"
#include "svam/io.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int svam_cli_boolean(int argc, char **argv);

static void boolean_usage(FILE *f)
{
    fprintf(f,
            "usage: svam boolean A (intersect|union|difference) B -o OUT [--grid-step S]\n"
            "                    [--no-check-inputs]\n"
            "Exact Boolean of two closed, oriented, manifold meshes (STL/OBJ). Both are snapped\n"
            "to a common grid (the step is printed; --grid-step sets it, rounded down to a\n"
            "power of two), every decision is exact, and the result is checked (closed,\n"
            "manifold, outward, no self-intersection) before it is written.\n"
            "  -o OUT               result file; the format follows the extension\n"
            "  --grid-step S        snapping step in model units (default: automatic)\n"
            "  --no-check-inputs    do not refuse open / non-manifold inputs\n"
            "Exit status: 0 done, 1 the Boolean failed (bad input mesh, ...), 2 bad usage or\n"
            "a file cannot be read or written.\n");
}

static int parse_op(const char *s, svam_csg_op *op)
{
    if (!strcmp(s, "intersect") || !strcmp(s, "intersection"))
        *op = SVAM_CSG_INTERSECTION;
    else if (!strcmp(s, "union"))
        *op = SVAM_CSG_UNION;
    else if (!strcmp(s, "difference") || !strcmp(s, "minus") || !strcmp(s, "subtract"))
        *op = SVAM_CSG_DIFFERENCE;
    else
        return 0;
    return 1;
}

int svam_cli_boolean(int argc, char **argv)
{
    const char *pos[3] = {NULL, NULL, NULL}, *out = NULL;
    int npos = 0, i, rc = 0;
    svam_csg_options opt;
    svam_csg_op op = SVAM_CSG_INTERSECTION;
    svam_ctx ctx;
    svam_mesh a, b;
    svam_csg_result r;
    svam_status st;
    svam_csg_options_init(&opt);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            boolean_usage(stdout);
            return 0;
        } else if (!strcmp(argv[i], "-o") && i + 1 < argc) {
            out = argv[++i];
        } else if (!strcmp(argv[i], "--grid-step") && i + 1 < argc) {
            char *end;
            opt.grid_step = strtod(argv[++i], &end);
            if (*end || !(opt.grid_step > 0)) {
                fprintf(stderr, "svam boolean: --grid-step '%s' is not a positive number\n", argv[i]);
                return 2;
            }
        } else if (!strcmp(argv[i], "--no-check-inputs")) {
            opt.check_inputs = 0;
        } else if (npos < 3 && (argv[i][0] != '-' || argv[i][1] == '\0')) {
            pos[npos++] = argv[i];
        } else {
            fprintf(stderr, "svam boolean: unexpected argument '%s'\n", argv[i]);
            boolean_usage(stderr);
            return 2;
        }
    }
    if (npos != 3 || !out || !parse_op(pos[1], &op)) {
        if (npos == 3 && out)
            fprintf(stderr, "svam boolean: unknown operation '%s' (intersect, union, difference)\n",
                    pos[1]);
        boolean_usage(stderr);
        return 2;
    }
    svam_ctx_init(&ctx);
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(&r, 0, sizeof r);
    st = svam_io_read_mesh(&ctx, pos[0], NULL, &a);
    if (!st)
        st = svam_io_read_mesh(&ctx, pos[2], NULL, &b);
    if (st) {
        fprintf(stderr, "svam boolean: %s\n", ctx.message);
        rc = 2;
        goto done;
    }
    st = svam_csg_boolean(&ctx, &a, &b, op, &opt, &r);
    if (st) {
        fprintf(stderr, "svam boolean: %s (%s)\n", ctx.message, svam_status_name(st));
        rc = 1;
        goto done;
    }
    st = svam_io_write_mesh(&ctx, out, &r.mesh, SVAM_FORMAT_AUTO);
    if (st) {
        fprintf(stderr, "svam boolean: %s\n", ctx.message);
        rc = 2;
        goto done;
    }
    printf("%s: %zu triangles, %zu vertices (grid step %.17g)\n", out, r.mesh.nt, r.mesh.nv,
           r.grid_step_used);
done:
    svam_csg_result_free(&ctx, &r);
    svam_mesh_free(&ctx, &a);
    svam_mesh_free(&ctx, &b);
    return rc;
}
