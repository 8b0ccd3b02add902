/* tests/io/test_vrml.c — the VRML 2.0 reader: KiCad-style face sets read exactly, the
 * Transform composition against hand-computed images, DEF/USE, orientation kept through
 * mirrors and ccw FALSE, Switch choices, convex fans, and hostile inputs refused with the
 * file, the line and the defect, leaking nothing (allocation failures: test_io.c). */
#include "harness.h"
#include "svam/io.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define HEADER "#VRML V2.0 utf8\n"

/* A unit right tetrahedron, outward, as KiCad's exporter writes a shape (commas, a
 * material defined once and used again, the coordIndex before the coord). */
#define TETRA_FACES "coordIndex [0,2,1,-1,0,1,3,-1,0,3,2,-1,1,2,3,-1]"
#define TETRA_POINTS "coord Coordinate { point [0 0 0,1 0 0,0 1 0,0 0 1] }"
#define TETRA "IndexedFaceSet { " TETRA_FACES "\n" TETRA_POINTS " }"

static svam_status read_text(svam_ctx *ctx, const char *text, const char *name, svam_mesh *m)
{
    return svam_io_read_mesh_memory(ctx, text, strlen(text), name, SVAM_FORMAT_AUTO, NULL, m);
}

/* Six times the signed volume enclosed by the triangles (divergence theorem). */
static double six_volume(const svam_mesh *m)
{
    double v = 0;
    size_t t;
    for (t = 0; t < m->nt; t++) {
        const double *a = m->V + 3 * m->T[3 * t], *b = m->V + 3 * m->T[3 * t + 1],
                     *c = m->V + 3 * m->T[3 * t + 2];
        v += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
             a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    return v;
}

/* Is p (3 doubles) one of m's vertices within tol? */
static int has_vertex(const svam_mesh *m, double x, double y, double z, double tol)
{
    size_t i;
    for (i = 0; i < m->nv; i++)
        if (fabs(m->V[3 * i] - x) <= tol && fabs(m->V[3 * i + 1] - y) <= tol &&
            fabs(m->V[3 * i + 2] - z) <= tol)
            return 1;
    return 0;
}

TEST(vrml_kicad_style_face_set_reads_exact_coordinates_outward)
{
    const char *text = HEADER "#kicad StepUp wrl exported\n# a comment, with a [bracket]\n"
                              "Shape {\n appearance Appearance {material DEF PIN-01 Material {\n"
                              "  diffuseColor 0.824 0.82 0.781 transparency 0.0 } } }\n"
                              "Shape { geometry " TETRA "\n"
                              "appearance Appearance{material USE PIN-01 }\n}\n";
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "part.wrl", &m), SVAM_OK);
    CHECK(m.nt == 4 && m.nv == 12);
    CHECK(six_volume(&m) == 1.0); /* exact: the coordinates are small integers */
    CHECK(has_vertex(&m, 0, 0, 1, 0) && has_vertex(&m, 1, 0, 0, 0));
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(vrml_transform_applies_scale_rotation_center_translation_in_order)
{
    /* p' = T·C·R·S·(-C)·p with T = (0,0,3), C = (1,0,0), S = diag(2,1,1), R = 90° about z
     * ((x,y,z) → (-y,x,z)):  (0,0,0) → (-1,0,0) → (-2,0,0) → (0,-2,0) → (1,-2,0) → (1,-2,3);
     * (1,0,0) → (1,0,3);  (0,1,0) → (-1,1,0) → (-2,1,0) → (-1,-2,0) → (0,-2,3);
     * (0,0,1) → (1,-2,4). The map has determinant 2. */
    const char *text = HEADER "Transform { translation 0 0 3 rotation 0 0 1 1.5707963267948966"
                              " scale 2 1 1 center 1 0 0 children [ Shape { geometry " TETRA
                              " } ] }";
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "xf.wrl", &m), SVAM_OK);
    CHECK(m.nt == 4);
    CHECK(has_vertex(&m, 1, 0, 3, 1e-12));
    CHECK(has_vertex(&m, 0, -2, 3, 1e-12));
    CHECK(has_vertex(&m, 1, -2, 3, 1e-12));
    CHECK(has_vertex(&m, 1, -2, 4, 1e-12));
    CHECK_NEAR(six_volume(&m), 2.0, 1e-12);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(vrml_use_instances_again_and_mirrors_keep_the_outward_orientation)
{
    /* The tetrahedron, then a mirrored copy (scale -1 1 1) shifted along x, then a copy with
     * ccw FALSE and reversed faces: all three enclose +1/6 each. */
    const char *text =
        HEADER "DEF T Shape { geometry " TETRA " }\n"
               "Transform { translation 5 0 0 scale -1 1 1 children USE T }\n"
               "Transform { translation 0 5 0 children Shape { geometry IndexedFaceSet {"
               " ccw FALSE coordIndex [0,1,2,-1,0,3,1,-1,0,2,3,-1,1,3,2]\n" TETRA_POINTS " } } }";
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "use.wrl", &m), SVAM_OK);
    CHECK(m.nt == 12);
    CHECK_NEAR(six_volume(&m), 3.0, 1e-12);
    CHECK(has_vertex(&m, 4, 0, 0, 1e-12)); /* the mirrored (1,0,0) */
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(vrml_switch_contributes_only_its_chosen_child)
{
    const char *text = HEADER "Switch { whichChoice 1 choice [ Shape { geometry " TETRA " }\n"
                              "Transform { scale 2 2 2 children Shape { geometry " TETRA
                              " } } ] }\nSwitch { choice [ Shape { geometry " TETRA " } ] }";
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "switch.wrl", &m), SVAM_OK);
    CHECK(m.nt == 4);
    CHECK_NEAR(six_volume(&m), 8.0, 1e-12); /* the scaled one; the default choice is none */
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

TEST(vrml_convex_polygons_are_fan_split_from_the_first_corner)
{
    /* a unit cube of six quads (the last without its -1) */
    const char *text = HEADER "Shape { geometry IndexedFaceSet { coord Coordinate { point [\n"
                              "0 0 0, 1 0 0, 1 1 0, 0 1 0, 0 0 1, 1 0 1, 1 1 1, 0 1 1 ] }\n"
                              "coordIndex [ 0 3 2 1 -1 4 5 6 7 -1 0 1 5 4 -1 2 3 7 6 -1\n"
                              "1 2 6 5 -1 0 4 7 3 ] } }";
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    test_ctx_init(&ctx, &ta);
    CHECK_STATUS(read_text(&ctx, text, "cube.wrl", &m), SVAM_OK);
    CHECK(m.nt == 12);
    CHECK(six_volume(&m) == 6.0);
    /* the first triangle is (0,3,2) of the first quad */
    CHECK(m.V[3 * m.T[0]] == 0 && m.V[3 * m.T[1] + 1] == 1 && m.V[3 * m.T[2]] == 1);
    svam_mesh_free(&ctx, &m);
    CHECK_NO_LEAKS(&ta);
}

typedef struct hostile_vrml {
    const char *name;
    const char *text;
    svam_status status;
    const char *defect;
    const char *where;
} hostile_vrml;

#define SQUARE_POINTS "coord Coordinate { point [0 0 0, 2 0 0, 1 1 0, 2 2 0, 0 2 0] }"

static const hostile_vrml hostile[] = {
    {"empty.wrl", "", SVAM_E_PARSE, "empty file", ""},
    {"v1.wrl", "#VRML V1.0 ascii\nSeparator { }", SVAM_E_UNSUPPORTED, "VRML 1.0", "line 1"},
    {"noheader.wrl", "Shape { }", SVAM_E_PARSE, "not a VRML 2.0 file", "line 1"},
    {"nofaces.wrl", HEADER "Shape { }", SVAM_E_PARSE, "no triangles", ""},
    {"unknown_node.wrl", HEADER "\nGroup { children [ Frobnicate { } ] }", SVAM_E_PARSE,
     "unknown node type 'Frobnicate'", "line 3"},
    {"box.wrl", HEADER "Shape { geometry Box { size 1 1 1 } }", SVAM_E_UNSUPPORTED,
     "Box nodes are not supported", "line 2"},
    {"proto.wrl", HEADER "PROTO X [ ] { Group { } }", SVAM_E_UNSUPPORTED, "PROTO", "line 2"},
    {"bad_field.wrl", HEADER "Transform {\n translate 1 2 3 }", SVAM_E_PARSE,
     "'translate' is not a field of Transform", "line 3"},
    {"short_vec.wrl", HEADER "Transform { translation 1 2 }", SVAM_E_PARSE,
     "expected a number, found '}'", "line 2"},
    {"nan.wrl", HEADER "Shape { geometry IndexedFaceSet { coord Coordinate { point [\n0 0 nan]"
     " } coordIndex [0 0 0] } }", SVAM_E_PARSE, "'nan' is not a finite number", "line 3"},
    {"points_not_triples.wrl", HEADER "Shape { geometry IndexedFaceSet { coord Coordinate {"
     " point [0 0 0, 1 0 ] } } }", SVAM_E_PARSE, "expected a number, found ']'", "line 2"},
    {"index_range.wrl", HEADER "Shape { geometry IndexedFaceSet {\ncoordIndex [0 1 2 -1\n"
     "0 1 7 -1] " TETRA_POINTS " } }", SVAM_E_PARSE,
     "polygon 1 refers to point 7, but its Coordinate (line 4) has 4 points", "line 4"},
    {"index_negative.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 -2] "
     TETRA_POINTS " } }", SVAM_E_PARSE, "coordIndex -2 (only -1 separates", "line 2"},
    {"two_corners.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 -1] "
     TETRA_POINTS " } }", SVAM_E_PARSE, "polygon 0 has 2 corners", "line 2"},
    {"empty_polygon.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 2 -1 -1] "
     TETRA_POINTS " } }", SVAM_E_PARSE, "empty polygon", "line 2"},
    {"no_coord.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 2] } }",
     SVAM_E_PARSE, "no Coordinate node", "line 2"},
    {"concave.wrl", HEADER "Shape { geometry IndexedFaceSet { " SQUARE_POINTS "\n"
     "coordIndex [0 1 2 3 4] } }", SVAM_E_PARSE, "polygon 0 (5 corners) is not convex",
     "line 3"},
    {"convex_false.wrl", HEADER "Shape { geometry IndexedFaceSet { convex FALSE " SQUARE_POINTS
     " coordIndex [0 1 3 4 -1 0 1 2 3 4] } }", SVAM_E_UNSUPPORTED,
     "polygon 1 (5 corners) is concave (convex FALSE)", "line 2"},
    {"undefined_use.wrl", HEADER "Group { children [\nUSE nothing ] }", SVAM_E_PARSE,
     "USE nothing: no node of that name", "line 3"},
    {"self_use.wrl", HEADER "DEF A Group { children [ USE A ] }", SVAM_E_PARSE,
     "USE A: no node of that name", "line 2"},
    {"unclosed.wrl", HEADER "Group { children [ Shape { geometry " TETRA " }", SVAM_E_PARSE,
     "found the end of the file", "line 3"},
    {"string.wrl", HEADER "WorldInfo { title \"never closed }", SVAM_E_PARSE,
     "string never closed", "line 2"},
    {"zero_axis.wrl", HEADER "Transform { rotation 0 0 0 1 }", SVAM_E_PARSE,
     "rotation about the zero axis", "line 2"},
    {"big_int.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 99999999999] } }",
     SVAM_E_PARSE, "out of 32-bit range", "line 2"},
    {"float_index.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 2.5] } }",
     SVAM_E_PARSE, "expected an integer, found '2.5'", "line 2"},
    {"no_value.wrl", HEADER "Material { diffuseColor }", SVAM_E_PARSE,
     "field 'diffuseColor' has no value", "line 2"},
    {"eof_number.wrl", HEADER "DEF T Transform { translation ", SVAM_E_PARSE,
     "expected a number, found the end of the file", "line 2"},
    {"twice.wrl", HEADER "Shape { geometry IndexedFaceSet { coordIndex [0 1 2] coordIndex [0]"
     " } }", SVAM_E_PARSE, "coordIndex given twice", "line 2"},
};

TEST(vrml_hostile_inputs_fail_with_status_file_line_and_defect)
{
    size_t i;
    for (i = 0; i < N_CASES(hostile); i++) {
        const hostile_vrml *h = &hostile[i];
        svam_ctx ctx;
        test_alloc ta;
        svam_mesh m;
        svam_status s;
        test_ctx_init(&ctx, &ta);
        memset(&m, 0xab, sizeof m);
        s = read_text(&ctx, h->text, h->name, &m);
        CHECK_MSG(s == h->status, "%s: status %s, message \"%s\"", h->name, svam_status_name(s),
                  ctx.message);
        CHECK_MSG(strstr(ctx.message, h->name) != NULL, "%s: not named in \"%s\"", h->name,
                  ctx.message);
        CHECK_MSG(strstr(ctx.message, h->defect) != NULL, "%s: '%s' not in \"%s\"", h->name,
                  h->defect, ctx.message);
        CHECK_MSG(strstr(ctx.message, h->where) != NULL, "%s: '%s' not in \"%s\"", h->name,
                  h->where, ctx.message);
        CHECK(m.V == NULL && m.T == NULL && m.nv == 0 && m.nt == 0);
        CHECK_NO_LEAKS(&ta);
    }
}

/* A chain of DEFs each using the previous one ten times: 10^k instances from a few
 * hundred bytes. It must stop at the limit, quickly, not expand. */
TEST(vrml_exponential_use_chains_stop_at_the_limit)
{
    char text[8192];
    size_t n;
    int k, j;
    svam_ctx ctx;
    test_alloc ta;
    svam_mesh m;
    svam_status s;
    n = (size_t)snprintf(text, sizeof text, HEADER "DEF L0 Shape { geometry " TETRA " }\n");
    for (k = 1; k <= 12; k++) {
        n += (size_t)snprintf(text + n, sizeof text - n, "DEF L%d Group { children [", k);
        for (j = 0; j < 10; j++)
            n += (size_t)snprintf(text + n, sizeof text - n, " USE L%d", k - 1);
        n += (size_t)snprintf(text + n, sizeof text - n, " ] }\n");
    }
    CHECK(n < sizeof text);
    test_ctx_init(&ctx, &ta);
    s = read_text(&ctx, text, "laughs.wrl", &m);
    CHECK_MSG(s == SVAM_E_LIMIT, "status %s: %s", svam_status_name(s), ctx.message);
    CHECK(strstr(ctx.message, "laughs.wrl") != NULL);
    CHECK_NO_LEAKS(&ta);
}

TEST(vrml_extension_or_header_selects_the_reader)
{
    const char *text = HEADER "Shape { geometry " TETRA " }";
    svam_ctx ctx;
    svam_mesh m;
    svam_ctx_init(&ctx);
    /* no extension: the "#VRML" header decides */
    CHECK_STATUS(read_text(&ctx, text, "noext", &m), SVAM_OK);
    CHECK(m.nt == 4);
    svam_mesh_free(&ctx, &m);
    CHECK_STATUS(svam_io_read_mesh_memory(&ctx, text, strlen(text), "x.stl", SVAM_FORMAT_VRML,
                                          NULL, &m),
                 SVAM_OK);
    svam_mesh_free(&ctx, &m);
}

static const test_case cases[] = {
    T(vrml_kicad_style_face_set_reads_exact_coordinates_outward),
    T(vrml_transform_applies_scale_rotation_center_translation_in_order),
    T(vrml_use_instances_again_and_mirrors_keep_the_outward_orientation),
    T(vrml_switch_contributes_only_its_chosen_child),
    T(vrml_convex_polygons_are_fan_split_from_the_first_corner),
    T(vrml_hostile_inputs_fail_with_status_file_line_and_defect),
    T(vrml_exponential_use_chains_stop_at_the_limit),
    T(vrml_extension_or_header_selects_the_reader),
};

int main(int argc, char **argv) { return test_main(argc, argv, cases, N_CASES(cases)); }
